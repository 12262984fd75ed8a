// static/js/model.js: the drillstring builder (material, sections, components, ends, mud,
// damping) and its sketch to scale. The model is held in SI numbers (DESIGN 5.1); inputs show
// it in the chosen unit system and accept either a number in the shown unit or
// "<number> <unit>".
import { $, el, fmt, clone, niceStep, clearFieldError, showFieldError } from "./dom.js";
import { dispUnit, parseQuantity, toDisp, fromSIstr, siUnit, factorOf, dimOf } from "./units.js";

function modelEdited() { const st = $("model-status"); if (!/edited/.test(st.textContent)) st.textContent += (st.textContent ? ", " : "") + "edited"; }
// Editable leaves: [path inside the model, quantity]. Other keys of a loaded model are kept.
export const MATERIAL_FIELDS = [["youngs_modulus", "modulus", "Young's modulus"], ["shear_modulus", "modulus", "shear modulus"],
  ["density", "density", "density"], ["poisson_ratio", "ratio", "Poisson ratio"],
  ["shear_coefficient", "ratio", "shear coefficient"]];
export const SECTION_FIELDS = [["length", "length"], ["outer_diameter", "diameter"], ["inner_diameter", "diameter"]];
export const COMPONENT_TYPES = ["stabilizer", "shock_sub", "mass", "sensor"];
export const COMPONENT_FIELDS = [["at", "length", "at"], ["stiffness", "stiffness", "stiffness"], ["damping", "damping", "damping"],
  ["mass", "mass", "mass"]];
export const COMPONENT_USES = { stabilizer: ["at", "stiffness"], shock_sub: ["at", "stiffness", "damping"],
  mass: ["at", "mass"], sensor: ["at"] };
export const TOP_AXIAL = [["mass", "mass"], ["stiffness", "stiffness"], ["damping", "damping"]];
export const TOP_TORS = [["inertia", "inertia"], ["stiffness", "rot_stiffness"], ["damping", "rot_damping"]];
export const MUD_FIELDS = [["density", "mud_density", "density"], ["viscosity", "viscosity", "viscosity"],
  ["added_mass_coefficient", "ratio", "added-mass coefficient"]];

export let model = emptyModel();
// The model's name as the dashboard shows it (the history, the report); the API's model has
// none, so it stays in this browser: the name field, else where the model came from.
export function modelName() {
  const n = $("model-name");
  const v = n && n.value.trim();
  return v || ($("model-status") ? $("model-status").textContent.replace(/^loaded /, "") : "") || "";
}
export function setModel(m) { model = m; }
export function emptyModel() {
  return { material: { youngs_modulus: 210e9, shear_modulus: 81e9, density: 7800, poisson_ratio: 0.3 },
    sections: [], components: [], top: {}, bit: {} };
}
// Convert every quantity string of a loaded model to SI numbers (unknown units stay strings,
// for the server to judge).
export function toSI(v, q) {
  if (typeof v !== "string" || !q) return v;
  const dim = dimOf(q);
  const base = dim ? siUnit(dim) : undefined;
  const r = parseQuantity(v, q, base);
  return r.error || r.si === null ? v : r.si;
}
export function normaliseModel(m) {
  m = clone(m || {});
  const conv = (obj, fields) => { if (obj && typeof obj === "object") for (const [k, q] of fields) if (k in obj) obj[k] = toSI(obj[k], q); };
  conv(m.material, MATERIAL_FIELDS);
  m.sections = m.sections || [];
  for (const s of m.sections) { conv(s, SECTION_FIELDS); if (s.material) conv(s.material, MATERIAL_FIELDS); }
  m.components = m.components || [];
  for (const c of m.components) conv(c, COMPONENT_FIELDS);
  m.top = m.top || {};
  m.bit = m.bit || {};
  if (m.top.axial && typeof m.top.axial === "object") conv(m.top.axial, TOP_AXIAL);
  if (m.top.torsional && typeof m.top.torsional === "object") conv(m.top.torsional, TOP_TORS);
  conv(m.bit, [["mass", "mass"], ["inertia", "inertia"]]);
  if (m.mud) conv(m.mud, MUD_FIELDS);
  if (m.damping) conv(m.damping, [["coefficient", "dist_damping"]]);
  return m;
}
// Empty values and empty objects dropped (an optional sub-object the form shows is not sent
// until one of its fields is filled).
export function prune(v) {
    if (Array.isArray(v)) return v.map(prune);
    if (v && typeof v === "object") {
      const o = {};
      for (const [k, x] of Object.entries(v)) {
        const p = prune(x);
        if (p === null || p === undefined || p === "") continue;
        if (typeof p === "object" && !Array.isArray(p) && Object.keys(p).length === 0) continue;
        o[k] = p;
      }
      return o;
    }
    return v;
}
export const modelForRequest = () => prune(model);

// One quantity input bound to obj[key]; data-path names it for the server's error paths.
export function qInput(obj, key, q, path, label, onchange) {
  const v = obj[key];
  const inp = el("input", { type: "text", inputmode: "decimal", "data-path": path, "data-q": q, "aria-label": label,
    value: v === undefined || v === null ? "" : typeof v === "number" ? fromSIstr(v, q) : String(v), size: 9 });
  inp.addEventListener("change", () => {
    clearFieldError(inp);
    const t = inp.value.trim();
    if (t === "") { delete obj[key]; }
    else if (key === "stiffness" && t === "rigid") { obj[key] = "rigid"; }
    else {
      const r = parseQuantity(t, q);
      if (r.error) { showFieldError(inp, r.error); return; }
      obj[key] = r.si;
      inp.value = fromSIstr(r.si, q);
    }
    drawSketch();
    modelEdited();
    if (onchange) onchange();
  });
  return inp;
}
export const unitCell = (q) => el("span", { class: "unit", text: dispUnit(q) });
export function field(labelText, input, q) {
  return el("label", { class: "field" }, el("span", { class: "lbl", text: labelText }), input, q ? unitCell(q) : null);
}
export function selectFor(obj, key, options, path, label, onchange) {
  const s = el("select", { "data-path": path, "aria-label": label });
  const cur = obj[key] === undefined ? "" : typeof obj[key] === "object" ? "(object)" : String(obj[key]);
  for (const o of options) s.append(el("option", { value: o, text: o === "" ? "—" : o, selected: o === cur }));
  if (cur && !options.includes(cur)) s.append(el("option", { value: cur, text: cur, selected: true }));
  s.addEventListener("change", () => {
    clearFieldError(s);
    if (s.value === "") delete obj[key];
    else if (s.value !== "(object)") obj[key] = s.value;
    if (onchange) onchange();
  });
  return s;
}

export function renderModel() {
  const f = $("model-form");
  f.replaceChildren();
  // material
  model.material = model.material || {};
  const mat = el("fieldset", {}, el("legend", { text: "Material" }));
  for (const [k, q, lbl] of MATERIAL_FIELDS) mat.append(field(lbl, qInput(model.material, k, q, "model.material." + k, lbl), q === "ratio" ? null : q));
  f.append(mat);
  // sections
  const secs = el("fieldset", {}, el("legend", { text: "Sections, top to bit" }));
  const st = el("table", { class: "grid", id: "sections" });
  st.append(el("thead", {}, el("tr", {}, el("th", { text: "#" }), el("th", { text: "name" }),
    el("th", { text: "length (" + dispUnit("length") + ")" }), el("th", { text: "OD (" + dispUnit("diameter") + ")" }),
    el("th", { text: "ID (" + dispUnit("diameter") + ")" }), el("th", { text: "top at (" + dispUnit("length") + ")" }), el("th", {}))));
  const tb = el("tbody");
  let depth = 0;
  model.sections.forEach((s, i) => {
    const p = "model.sections[" + i + "].";
    const name = el("input", { type: "text", value: s.name || "", size: 6, "data-path": p + "name", "aria-label": "section " + (i + 1) + " name" });
    name.addEventListener("change", () => { s.name = name.value; });
    const row = el("tr", {}, el("td", { text: i + 1 }), el("td", {}, name));
    for (const [k, q] of SECTION_FIELDS)
      row.append(el("td", {}, qInput(s, k, q, p + k, "section " + (i + 1) + " " + k.replace("_", " "), renderModelSoon)));
    row.append(el("td", { class: "num", text: typeof depth === "number" ? fromSIstr(depth, "length") : "" }));
    row.append(el("td", {}, el("button", { type: "button", class: "small secondary", "aria-label": "remove section " + (i + 1),
      text: "×", onclick: () => { model.sections.splice(i, 1); renderModel(); } })));
    depth = typeof s.length === "number" ? depth + s.length : NaN;
    tb.append(row);
  });
  st.append(tb);
  secs.append(st, el("button", { type: "button", id: "add-section", class: "secondary", text: "Add section", onclick: () => {
    const last = model.sections[model.sections.length - 1];
    model.sections.push({ name: "s" + (model.sections.length + 1), inner_diameter: last ? last.inner_diameter : undefined });
    renderModel();
  } }), el("span", { class: "muted", text: " total length " + (isFinite(depth) ? fromSIstr(depth, "length") + " " + dispUnit("length") : "?") }));
  f.append(secs);
  // components
  const comps = el("fieldset", {}, el("legend", { text: "Components along the string" }));
  const ct = el("table", { class: "grid", id: "components" });
  ct.append(el("thead", {}, el("tr", {}, el("th", { text: "type" }), el("th", { text: "name" }),
    ...COMPONENT_FIELDS.map(([, q, l]) => el("th", { text: l + " (" + dispUnit(q) + ")" })), el("th", {}))));
  const cb = el("tbody");
  model.components.forEach((c, i) => {
    const p = "model.components[" + i + "].";
    const name = el("input", { type: "text", value: c.name || "", size: 7, "data-path": p + "name", "aria-label": "component " + (i + 1) + " name" });
    name.addEventListener("change", () => { c.name = name.value || undefined; });
    const row = el("tr", {}, el("td", {}, selectFor(c, "type", COMPONENT_TYPES, p + "type", "component " + (i + 1) + " type", renderModel)), el("td", {}, name));
    for (const [k, q, l] of COMPONENT_FIELDS) {
      const used = (COMPONENT_USES[c.type] || []).includes(k);
      const inp = qInput(c, k, q, p + k, "component " + (i + 1) + " " + l);
      if (!used) { inp.disabled = true; inp.value = ""; }
      row.append(el("td", {}, inp));
    }
    row.append(el("td", {}, el("button", { type: "button", class: "small secondary", text: "×", "aria-label": "remove component " + (i + 1),
      onclick: () => { model.components.splice(i, 1); renderModel(); } })));
    cb.append(row);
  });
  ct.append(cb);
  comps.append(ct, el("button", { type: "button", id: "add-component", class: "secondary", text: "Add component",
    onclick: () => { model.components.push({ type: "stabilizer", at: 0, stiffness: 1e6 }); renderModel(); } }),
  el("span", { class: "muted", text: " stabilizer stiffness may be \"rigid\"" }));
  f.append(comps);
  // ends
  const ends = el("fieldset", {}, el("legend", { text: "Top and bit boundaries" }));
  const top = model.top = model.top || {};
  const bit = model.bit = model.bit || {};
  const endSpring = (obj, key, fields, path, title) => {
    const box = el("div", { class: "end" }, el("strong", { text: title + " " }));
    const mode = el("select", { "aria-label": title + " boundary", "data-path": path });
    const cur = obj[key] === undefined ? "" : typeof obj[key] === "object" ? "springs" : obj[key];
    for (const o of ["", "free", "fixed", "springs"]) mode.append(el("option", { value: o, text: o || "—", selected: o === cur }));
    mode.addEventListener("change", () => {
      if (mode.value === "") delete obj[key]; else if (mode.value === "springs") obj[key] = typeof obj[key] === "object" ? obj[key] : {};
      else obj[key] = mode.value;
      renderModel();
    });
    box.append(mode);
    if (typeof obj[key] === "object") for (const [k, q] of fields) box.append(field(k, qInput(obj[key], k, q, path + "." + k, title + " " + k), q));
    return box;
  };
  ends.append(endSpring(top, "axial", TOP_AXIAL, "model.top.axial", "top axial (hook)"));
  ends.append(endSpring(top, "torsional", TOP_TORS, "model.top.torsional", "top torsional (rotary table)"));
  top.lateral = top.lateral || {};
  ends.append(el("div", { class: "end" }, el("strong", { text: "top lateral " }),
    selectFor(top.lateral, "boundary", ["", "clamped", "pinned", "guided", "free"], "model.top.lateral.boundary", "top lateral boundary")));
  ends.append(el("div", { class: "end" }, el("strong", { text: "bit " }),
    field("mass", qInput(bit, "mass", "mass", "model.bit.mass", "bit mass"), "mass"),
    field("axial", selectFor(bit, "axial", ["", "free", "fixed"], "model.bit.axial", "bit axial")),
    field("torsional", selectFor(bit, "torsional", ["", "free", "fixed"], "model.bit.torsional", "bit torsional")),
    field("lateral", selectFor(bit, "lateral", ["", "free", "pinned", "clamped"], "model.bit.lateral", "bit lateral"))));
  f.append(ends);
  // mud, damping, curvature
  const env = el("fieldset", {}, el("legend", { text: "Mud, damping, curvature" }));
  model.mud = model.mud || {};
  for (const [k, q, l] of MUD_FIELDS) env.append(field("mud " + l, qInput(model.mud, k, q, "model.mud." + k, "mud " + l), q === "ratio" ? null : q));
  model.damping = model.damping || {};
  env.append(field("damping model", selectFor(model.damping, "model", ["", "none", "viscous", "squire_whitehouse"], "model.damping.model", "damping model")));
  env.append(field("coefficient", qInput(model.damping, "coefficient", "dist_damping", "model.damping.coefficient", "damping coefficient"), "dist_damping"));
  env.append(field("k_gamma", qInput(model.damping, "k_gamma", "ratio", "model.damping.k_gamma", "k gamma")));
  model.curvature = model.curvature || {};
  env.append(field("curvature ratio", qInput(model.curvature, "ratio", "ratio", "model.curvature.ratio", "curvature ratio")));
  f.append(env);
  drawSketch();
}
let renderPending = 0;
export function renderModelSoon() {
  // re-render for the depth column without losing focus order: after the change event.
  clearTimeout(renderPending);
  renderPending = setTimeout(() => {
    const active = document.activeElement && document.activeElement.dataset.path;
    renderModel();
    const again = active && document.querySelector('[data-path="' + CSS.escape(active) + '"]');
    if (again) again.focus();
  }, 0);
}

// The sketch: depth to scale, diameters exaggerated so the largest OD is 50 px wide.
export function drawSketch() {
  const svg = $("sketch");
  const NS = "http://www.w3.org/2000/svg";
  const mk = (tag, a) => { const e = document.createElementNS(NS, tag); for (const [k, v] of Object.entries(a)) e.setAttribute(k, v); return e; };
  svg.replaceChildren();
  const secs = model.sections.filter((s) => typeof s.length === "number" && s.length > 0);
  const total = secs.reduce((a, s) => a + s.length, 0);
  const H = 520, top = 20, cx = 130;
  if (!total) { svg.append(mk("text", { x: 10, y: 40, class: "muted" })); svg.lastChild.textContent = "no sections"; return; }
  const maxOD = Math.max(...secs.map((s) => (typeof s.outer_diameter === "number" ? s.outer_diameter : 0)), 1e-3);
  const dy = H / total, dx = 50 / maxOD;
  $("sketch-exag").textContent = fmt(dx / dy, 3);
  let z = 0;
  for (const s of secs) {
    const od = typeof s.outer_diameter === "number" ? s.outer_diameter : maxOD / 2;
    const id = typeof s.inner_diameter === "number" ? s.inner_diameter : 0;
    const y = top + z * dy, h = Math.max(s.length * dy, 0.5);
    svg.append(mk("rect", { x: cx - od * dx / 2, y, width: od * dx, height: h, class: "pipe" }));
    if (id > 0 && id < od) svg.append(mk("rect", { x: cx - id * dx / 2, y, width: id * dx, height: h, class: "bore" }));
    z += s.length;
  }
  // depth ticks
  const step = niceStep(toDisp(total, "length") / 6);
  for (let d = 0; d <= toDisp(total, "length") + 1e-9; d += step) {
    const y = top + (d * factorOf("length", dispUnit("length"))) * dy;
    svg.append(mk("line", { x1: 52, x2: 58, y1: y, y2: y, class: "tick" }));
    const t = mk("text", { x: 50, y: y + 4, "text-anchor": "end", class: "ticklbl" });
    t.textContent = fmt(d, 4);
    svg.append(t);
  }
  const u = mk("text", { x: 4, y: 12, class: "ticklbl" });
  u.textContent = "depth (" + dispUnit("length") + ")";
  svg.append(u);
  for (const c of model.components) {
    if (typeof c.at !== "number") continue;
    const y = top + c.at * dy;
    const mark = { stabilizer: "stab", shock_sub: "shock", mass: "mass", sensor: "sensor" }[c.type] || "mass";
    svg.append(mk("rect", { x: cx - 34, y: y - 3, width: 68, height: 6, class: "comp " + mark }));
    const t = mk("text", { x: cx + 38, y: y + 4, class: "ticklbl" });
    t.textContent = c.name || c.type;
    svg.append(t);
  }
  const bt = mk("text", { x: cx - 8, y: top + H + 14, class: "ticklbl" });
  bt.textContent = "bit";
  svg.append(bt);
}
