// static/app.js: the drilldyn dashboard. Views: drillstring editor (sections, components,
// ends, mud, damping; SI/oilfield units; sketch to scale; JSON save/load), analysis (a params
// form generated from GET /api/v1/kinds, submit, progress, cancel, results drawn per kind),
// logs (upload with progress, column preview, channel mapping, contact sensors of identify.whirl)
// and job history. Quantity parameters of the params form show the chosen unit system too and
// are sent as "<number> <unit>" strings in units the server accepts (api/units.c).
// No framework. Every value from the server is inserted as text, never as HTML.
// The model is held in SI numbers (DESIGN 5.1); inputs show it in the chosen unit system and
// accept either a number in the shown unit or "<number> <unit>".
"use strict";

/* ---------- small helpers ---------- */
const $ = (id) => document.getElementById(id);
function el(tag, attrs, ...kids) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === undefined || v === null || v === false) continue;
    if (k === "text") e.textContent = String(v);
    else if (k === "class") e.className = v;
    else if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v === true ? "" : String(v));
  }
  for (const c of kids) if (c !== null && c !== undefined) e.append(c);
  return e;
}
/* An API key, when the server asks for one (auth on): kept in this browser only and sent
 * as a bearer token with every API call. */
const KEY_STORE = "drilldyn.apikey";
function apiKey() { try { return localStorage.getItem(KEY_STORE) || ""; } catch (e) { return ""; } }
function withKey(opts) {
  const o = Object.assign({}, opts || {});
  const k = apiKey();
  if (k) o.headers = Object.assign({}, o.headers || {}, { Authorization: "Bearer " + k });
  return o;
}
const api = (path, opts) => fetch(path, withKey(opts)).then(async (r) => {
  const text = await r.text();
  let body = null;
  try { body = text ? JSON.parse(text) : null; } catch (e) { body = text; }
  return { status: r.status, body };
});
function errorText(r) {
  const e = r.body && r.body.error;
  if (!e) return "HTTP " + r.status;
  return e.message + (e.path ? " (" + e.path + ")" : "");
}
const clone = (v) => JSON.parse(JSON.stringify(v));
function fmt(v, digits) {
  if (typeof v !== "number" || !isFinite(v)) return v === null || v === undefined ? "" : String(v);
  if (v === 0) return "0";
  const a = Math.abs(v);
  if (a >= 1e-3 && a < 1e7) return String(Number(v.toPrecision(digits || 6)));
  return v.toExponential((digits || 6) - 1).replace(/\.?0+e/, "e");
}

/* ---------- units (DESIGN 5.1) ---------- */
// symbol -> [dimension, SI factor]
const UNITS = {
  m: ["L", 1], mm: ["L", 1e-3], cm: ["L", 1e-2], km: ["L", 1e3], in: ["L", 0.0254], ft: ["L", 0.3048],
  kg: ["M", 1], g: ["M|A", 1e-3], t: ["M", 1e3], lbm: ["M", 0.45359237],
  N: ["F", 1], kN: ["F", 1e3], MN: ["F", 1e6], lbf: ["F", 4.4482216152605], klbf: ["F", 4448.2216152605],
  kgf: ["F", 9.80665], tf: ["F", 9806.65],
  Pa: ["P", 1], kPa: ["P", 1e3], MPa: ["P", 1e6], GPa: ["P", 1e9], psi: ["P", 6894.757293168], ksi: ["P", 6894757.293168],
  "kg/m3": ["D", 1], "g/cm3": ["D", 1e3], ppg: ["D", 119.826427316], "lbm/ft3": ["D", 16.0184633740],
  "N/m": ["K", 1], "kN/m": ["K", 1e3], "lbf/in": ["K", 175.126835246], "lb/in": ["K", 175.126835246],
  "N*s/m": ["C", 1], "N*s/m2": ["CL", 1], "kg*m2": ["J", 1], "N*m/rad": ["KR", 1], "N*m*s/rad": ["CR", 1],
  Hz: ["f", 1], "rad/s": ["f", 1 / (2 * Math.PI)], rpm: ["f", 1 / 60], s: ["T", 1], ms: ["T", 1e-3],
  "Pa*s": ["V", 1], cP: ["V", 1e-3], "m/s2": ["A", 1], rad: ["ang", 1], deg: ["ang", Math.PI / 180],
  // oilfield units of damping and rotation: all in api/units.c except lbf*s/ft2, which is only
  // shown (the model is sent in SI numbers; parameters are sent in accepted units, see PQ below)
  "lbf*s/in": ["C", 175.126835246], "lbf*s/ft2": ["CL", 4.4482216152605 / (0.3048 * 0.3048)],
  "lbm*ft2": ["J", 0.45359237 * 0.3048 * 0.3048], "lbf*ft/rad": ["KR", 4.4482216152605 * 0.3048],
  "lbf*ft*s/rad": ["CR", 4.4482216152605 * 0.3048], "m/s": ["vel", 1], "ft/s": ["vel", 0.3048],
};
// quantity -> [dimension, SI display unit, oilfield display unit]
const QTY = {
  length: ["L", "m", "ft"], diameter: ["L", "mm", "in"], mass: ["M", "kg", "lbm"], force: ["F", "kN", "klbf"],
  modulus: ["P", "GPa", "ksi"], density: ["D", "kg/m3", "lbm/ft3"], mud_density: ["D", "kg/m3", "ppg"],
  stiffness: ["K", "N/m", "lbf/in"], damping: ["C", "N*s/m", "lbf*s/in"], dist_damping: ["CL", "N*s/m2", "lbf*s/ft2"],
  inertia: ["J", "kg*m2", "lbm*ft2"], rot_stiffness: ["KR", "N*m/rad", "lbf*ft/rad"],
  rot_damping: ["CR", "N*m*s/rad", "lbf*ft*s/rad"], viscosity: ["V", "cP", "cP"], ratio: [null, "", ""],
  // quantities of the analysis parameters: both display units are in the server's list
  // (api/units.c), since parameters are sent as "<number> <unit>" in the shown unit
  p_length: ["L", "m", "ft"], p_small: ["L", "mm", "in"], p_force: ["F", "N", "lbf"], p_mass: ["M", "kg", "lbm"],
  p_stiffness: ["K", "N/m", "lbf/in"], p_damping: ["C", "N*s/m", "lbf*s/in"], p_freq: ["f", "Hz", "Hz"],
  p_rpm: ["f", "rpm", "rpm"], p_time: ["T", "s", "s"], p_angle: ["ang", "deg", "deg"], p_velocity: ["vel", "m/s", "ft/s"],
};
let unitSystem = "si";
const dispUnit = (q) => (q && QTY[q] ? QTY[q][unitSystem === "si" ? 1 : 2] : "");
// Parse "<number> <unit>" or a bare number (in `unit`) to SI; returns {si} or {error}.
function parseQuantity(text, q, unitForBare) {
  const s = String(text).trim();
  if (s === "") return { si: null };
  const m = /^([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*)$/.exec(s);
  if (!m) return { error: "not a number" };
  const v = Number(m[1]);
  const u = m[2].trim();
  if (!q || !QTY[q] || !QTY[q][0]) return u ? { error: "no unit expected" } : { si: v };
  if (!u) return { si: v * UNITS[unitForBare !== undefined ? unitForBare : dispUnit(q)][1] };
  const def = UNITS[u];
  if (!def) return { error: "unknown unit " + u };
  if (!def[0].split("|").includes(QTY[q][0])) return { error: "unit " + u + " is not a " + q.replace("_", " ") };
  return { si: v * def[1] };
}
const toDisp = (si, q) => (q && QTY[q] && QTY[q][0] ? si / UNITS[dispUnit(q)][1] : si);
const fromSIstr = (si, q) => fmt(toDisp(si, q), 6);

/* ---------- the drillstring model ---------- */
// Editable leaves: [path inside the model, quantity]. Other keys of a loaded model are kept.
const MATERIAL_FIELDS = [["youngs_modulus", "modulus", "Young's modulus"], ["shear_modulus", "modulus", "shear modulus"],
  ["density", "density", "density"], ["poisson_ratio", "ratio", "Poisson ratio"],
  ["shear_coefficient", "ratio", "shear coefficient"]];
const SECTION_FIELDS = [["length", "length"], ["outer_diameter", "diameter"], ["inner_diameter", "diameter"]];
const COMPONENT_TYPES = ["stabilizer", "shock_sub", "mass", "sensor"];
const COMPONENT_FIELDS = [["at", "length", "at"], ["stiffness", "stiffness", "stiffness"], ["damping", "damping", "damping"],
  ["mass", "mass", "mass"]];
const COMPONENT_USES = { stabilizer: ["at", "stiffness"], shock_sub: ["at", "stiffness", "damping"],
  mass: ["at", "mass"], sensor: ["at"] };
const TOP_AXIAL = [["mass", "mass"], ["stiffness", "stiffness"], ["damping", "damping"]];
const TOP_TORS = [["inertia", "inertia"], ["stiffness", "rot_stiffness"], ["damping", "rot_damping"]];
const MUD_FIELDS = [["density", "mud_density", "density"], ["viscosity", "viscosity", "viscosity"],
  ["added_mass_coefficient", "ratio", "added-mass coefficient"]];

let model = emptyModel();
function emptyModel() {
  return { material: { youngs_modulus: 210e9, shear_modulus: 81e9, density: 7800, poisson_ratio: 0.3 },
    sections: [], components: [], top: {}, bit: {} };
}
// Convert every quantity string of a loaded model to SI numbers (unknown units stay strings,
// for the server to judge).
function toSI(v, q) {
  if (typeof v !== "string" || !q) return v;
  const dim = QTY[q] && QTY[q][0];
  const base = dim ? Object.keys(UNITS).find((u) => UNITS[u][0].split("|").includes(dim) && UNITS[u][1] === 1) : undefined;
  const r = parseQuantity(v, q, base);
  return r.error || r.si === null ? v : r.si;
}
function normaliseModel(m) {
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
function prune(v) {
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
const modelForRequest = () => prune(model);

// One quantity input bound to obj[key]; data-path names it for the server's error paths.
function qInput(obj, key, q, path, label, onchange) {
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
const unitCell = (q) => el("span", { class: "unit", text: dispUnit(q) });
function field(labelText, input, q) {
  return el("label", { class: "field" }, el("span", { class: "lbl", text: labelText }), input, q ? unitCell(q) : null);
}
function selectFor(obj, key, options, path, label, onchange) {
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

function renderModel() {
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
function renderModelSoon() {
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
function drawSketch() {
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
    const y = top + (d * UNITS[dispUnit("length")][1]) * dy;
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
function niceStep(raw) {
  const p = Math.pow(10, Math.floor(Math.log10(raw || 1)));
  const n = raw / p;
  return (n < 1.5 ? 1 : n < 3.5 ? 2 : n < 7.5 ? 5 : 10) * p;
}

/* ---------- field errors (422 next to the offending field) ---------- */
function clearFieldError(inp) {
  inp.removeAttribute("aria-invalid");
  const m = inp.parentElement && inp.parentElement.querySelector(".field-error");
  if (m) m.remove();
}
function showFieldError(inp, message) {
  clearFieldError(inp);
  for (let d = inp.closest("details"); d; d = d.parentElement.closest("details")) d.open = true;
  inp.setAttribute("aria-invalid", "true");
  const msg = el("span", { class: "field-error", role: "alert", text: message, id: "err-" + Math.random().toString(36).slice(2) });
  inp.setAttribute("aria-describedby", msg.id);
  inp.after(msg);
}
function clearAllErrors() { for (const i of document.querySelectorAll("[aria-invalid]")) clearFieldError(i); }
// The input whose data-path is `path`, or of its nearest parent path.
function inputForPath(path) {
  let p = path;
  while (p) {
    const e = document.querySelector('[data-path="' + CSS.escape(p) + '"]');
    if (e) return e;
    const cut = Math.max(p.lastIndexOf("."), p.lastIndexOf("["));
    p = cut > 0 ? p.slice(0, cut) : "";
  }
  return null;
}

/* ---------- kinds and the params form ---------- */
let kinds = [];
const kindByName = (n) => kinds.find((k) => k.kind === n);
let paramsState = {};

function typesOf(s) { return s && s.type ? (Array.isArray(s.type) ? s.type : [s.type]) : []; }
function buildParamsForm(kind) {
  const form = $("params-form");
  form.replaceChildren();
  const k = kindByName(kind);
  if (!k) return;
  $("kind-summary").textContent = k.summary;
  const needsModel = !!(k.example && k.example.model);
  $("kind-model-note").textContent = needsModel ? "Runs on the drillstring of the Drillstring view." : "This kind takes no drillstring model.";
  $("kind-example-model").hidden = !needsModel;
  paramsState = clone((k.example && k.example.params) || {});
  paramQFields = [];
  const fs = el("fieldset", {}, el("legend", { text: "Parameters of " + kind }));
  addSchemaFields(fs, k.params_schema || {}, paramsState, "params");
  form.append(fs);
}
/* Quantity parameters (DESIGN 5.1). The schema marks a quantity by a type of both number and
 * string (or, for the untyped leaves of some kinds, by a "<number> <unit>" example); its
 * dimension comes from the unit of the example or default, else from the field's name. */
const PARAM_NAMES = [[/radius|clearance|diameter/, "p_small"], [/length|^at$/, "p_length"], [/rpm|rotation_speed/, "p_rpm"],
  [/frequency|lowpass|resolution|^min$|^max$/, "p_freq"], [/duration|window|^dt$|time/, "p_time"], [/wob|force|load|amplitude/, "p_force"],
  [/stiffness/, "p_stiffness"], [/damping/, "p_damping"], [/mass/, "p_mass"], [/angle|phase/, "p_angle"], [/velocity/, "p_velocity"]];
const PQ_OF_DIM = { F: "p_force", M: "p_mass", K: "p_stiffness", C: "p_damping", T: "p_time", ang: "p_angle", vel: "p_velocity" };
function unitOfString(v) {
  const m = typeof v === "string" ? /^\s*[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?\s*(\S+)\s*$/.exec(v) : null;
  return m && UNITS[m[1]] ? m[1] : null;
}
function paramQty(key, s, value) {
  const types = typesOf(s);
  const typed = types.includes("number") && types.includes("string");
  const u = unitOfString(value) || unitOfString(s.default);
  if (!typed && !(types.length === 0 && u)) return null;
  if (u) {
    const dim = UNITS[u][0].split("|")[0];
    if (dim === "L") return ["mm", "cm", "in"].includes(u) ? "p_small" : "p_length";
    if (dim === "f") return u === "rpm" ? "p_rpm" : "p_freq";
    if (PQ_OF_DIM[dim]) return PQ_OF_DIM[dim];
  }
  for (const [re, q] of PARAM_NAMES) if (re.test(key)) return q;
  return null;
}
// Quantity fields of the params form: converted when the unit switch flips.
let paramQFields = [];
const qString = (si, q) => Number(toDisp(si, q).toPrecision(12)) + " " + dispUnit(q);
function paramQInput(obj, key, q, path) {
  const f = { obj, key, q, si: null, input: null };
  const v = obj[key];
  if (typeof v === "number") f.si = v;
  else if (typeof v === "string") {
    const base = Object.keys(UNITS).find((x) => UNITS[x][0].split("|").includes(QTY[q][0]) && UNITS[x][1] === 1);
    const r = parseQuantity(v, q, base);
    if (!r.error && r.si !== null) f.si = r.si;
  }
  if (f.si !== null) obj[key] = qString(f.si, q);
  const inp = f.input = el("input", { type: "text", inputmode: "decimal", "data-path": path, "data-q": q, "aria-label": key, size: 14,
    value: f.si !== null ? fmt(toDisp(f.si, q), 6) : v === undefined || v === null ? "" : String(v) });
  inp.addEventListener("change", () => {
    clearFieldError(inp);
    const t = inp.value.trim();
    if (t === "") { delete obj[key]; f.si = null; return; }
    const r = parseQuantity(t, q);
    if (r.error) {
      // a word ("bit" for a position), a unit this page does not know or one of another
      // dimension: sent as typed, for the server to accept or answer 422 next to this field
      obj[key] = t; f.si = null; return;
    }
    f.si = r.si;
    obj[key] = qString(r.si, q);
    inp.value = fmt(toDisp(r.si, q), 6);
  });
  paramQFields.push(f);
  return inp;
}
function convertParamFields() {
  for (const f of paramQFields) {
    if (!f.input.isConnected) continue;
    const u = document.querySelector('[data-unit-for="' + CSS.escape(f.input.dataset.path) + '"]');
    if (u) u.textContent = dispUnit(f.q);
    if (f.si === null) continue;
    f.obj[f.key] = qString(f.si, f.q);
    f.input.value = fmt(toDisp(f.si, f.q), 6);
  }
}
function addSchemaFields(parent0, schema, obj, path) {
  const props = schema.properties || {};
  // required fields and those the example fills stay in view; the rest under "more"
  const more = el("details", { class: "more" }, el("summary", { text: "more parameters" }));
  const isSet = (v) => v !== undefined && v !== null && !(typeof v === "object" && !Array.isArray(v) && Object.keys(prune(v) || {}).length === 0);
  const keys = Object.keys(props);
  for (const k of Object.keys(obj)) if (!keys.includes(k)) keys.push(k);
  const req = schema.required || [];
  for (const key of keys) {
    const s = props[key] || {};
    let pq = null;
    const p = path + "." + key;
    const parent = req.includes(key) || isSet(obj[key]) ? parent0 : more;
    const types = typesOf(s);
    const label = key + (req.includes(key) ? " *" : "");
    const hint = s.description || (s.default !== undefined && s.default !== null ? "default " + JSON.stringify(s.default) : "");
    if (types.includes("object") && s.properties && !Array.isArray(obj[key])) {
      if (obj[key] === undefined) obj[key] = {};
      const sub = el("fieldset", { class: "sub" }, el("legend", { text: label }));
      if (s.description) sub.append(el("p", { class: "hint", text: s.description }));
      addSchemaFields(sub, s, obj[key], p);
      parent.append(sub);
      continue;
    }
    let input;
    if (s.enum) {
      input = el("select", { "data-path": p, "aria-label": key });
      if (!req.includes(key)) input.append(el("option", { value: "", text: "— default" + (s.default !== undefined ? " (" + s.default + ")" : "") }));
      for (const o of s.enum) input.append(el("option", { value: String(o), text: String(o), selected: obj[key] === o }));
      input.addEventListener("change", () => { clearFieldError(input); if (input.value === "") delete obj[key]; else obj[key] = input.value; });
    } else if (types.length === 1 && types[0] === "boolean") {
      input = el("input", { type: "checkbox", "data-path": p, "aria-label": key, checked: obj[key] === true || (obj[key] === undefined && s.default === true) });
      input.addEventListener("change", () => { obj[key] = input.checked; });
    } else if (types.includes("array") || types.includes("object") || (obj[key] !== undefined && typeof obj[key] === "object")) {
      input = el("textarea", { "data-path": p, "aria-label": key, rows: 2, cols: 40, spellcheck: "false" });
      input.value = obj[key] === undefined ? "" : JSON.stringify(obj[key]);
      input.addEventListener("change", () => {
        clearFieldError(input);
        if (input.value.trim() === "") { delete obj[key]; return; }
        try { obj[key] = JSON.parse(input.value); } catch (e) { showFieldError(input, "not valid JSON"); }
      });
    } else if ((pq = paramQty(key, s, obj[key]))) {
      input = paramQInput(obj, key, pq, p);
    } else {
      const numeric = types.length > 0 && types.every((t) => t === "integer" || t === "number" || t === "null");
      input = el("input", { type: "text", "data-path": p, "aria-label": key, size: 14, inputmode: numeric ? "decimal" : null,
        value: obj[key] === undefined || obj[key] === null ? "" : String(obj[key]) });
      input.addEventListener("change", () => {
        clearFieldError(input);
        const t = input.value.trim();
        if (t === "") { delete obj[key]; return; }
        const n = Number(t);
        if (numeric && !isFinite(n)) { showFieldError(input, "a number is expected"); return; }
        obj[key] = isFinite(n) && t !== "" && (numeric || /^[-+]?[\d.]+(e[-+]?\d+)?$/i.test(t)) ? n : t;
      });
    }
    const lab = el("label", { class: "field" }, el("span", { class: "lbl", text: label }), input, pq ? el("span", { class: "unit", "data-unit-for": p, text: dispUnit(pq) }) : null);
    if (hint) lab.append(el("span", { class: "hint", text: hint }));
    parent.append(lab);
  }
  if (more.children.length > 1) parent0.append(more);
}

/* ---------- running a job ---------- */
let currentJob = null;
let pollTimer = 0;
function buildRequest() {
  const kind = $("kind").value;
  const k = kindByName(kind);
  const body = { kind, params: prune(paramsState) };
  if (k && k.example && k.example.model) body.model = modelForRequest();
  const label = $("job-label").value.trim();
  if (label) body.label = label;
  return body;
}
async function runJob() {
  clearAllErrors();
  // commit any input still being typed into
  if (document.activeElement && document.activeElement.dispatchEvent) document.activeElement.dispatchEvent(new Event("change"));
  const status = $("run-status");
  status.className = "";
  status.textContent = "submitting…";
  status.dataset.status = "submitting";
  $("progress").hidden = true;
  $("cancel").hidden = true;
  $("result-area").replaceChildren();
  const r = await api("/api/v1/jobs", { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(buildRequest()) });
  if (r.status !== 200 && r.status !== 201) {
    status.className = "error";
    status.textContent = "Rejected: " + errorText(r);
    status.dataset.status = "rejected";
    const e = r.body && r.body.error;
    if (e && e.path) {
      const inp = inputForPath(e.path);
      if (inp) {
        if (inp.closest("#view-model")) showView("model");
        showFieldError(inp, e.message);
        inp.focus();
        status.textContent += " — see the marked field" + (inp.closest("#view-model") ? " in the Drillstring view" : "");
      }
    }
    return;
  }
  if (r.body.cached) noteCacheHit(r.body.id);
  trackJob(r.body);
}
// The server marks a cache hit only on the POST that found it; this browser remembers them
// for the history (a server-side count, if the job carries "cache_hits", is shown instead).
function cacheHits() { try { return JSON.parse(localStorage.getItem("drilldyn.cacheHits") || "{}"); } catch (e) { return {}; } }
function noteCacheHit(id) {
  const h = cacheHits();
  h[id] = (h[id] || 0) + 1;
  const keys = Object.keys(h);
  if (keys.length > 500) delete h[keys[0]];
  localStorage.setItem("drilldyn.cacheHits", JSON.stringify(h));
}
function trackJob(job) {
  currentJob = job;
  clearTimeout(pollTimer);
  const prog = $("progress");
  const status = $("run-status");
  const final = ["succeeded", "failed", "cancelled"].includes(job.status);
  prog.hidden = final;
  prog.value = job.progress || 0;
  $("cancel").hidden = final;
  status.className = "status-" + job.status;
  status.textContent = job.kind + " " + job.id + ": " + job.status + (job.cached ? " (cached result)" : "") +
    (job.status === "running" ? " " + Math.round(100 * (job.progress || 0)) + "%" : "") +
    (job.error ? " — " + job.error.message : "");
  status.dataset.status = job.status;
  if (job.status === "succeeded") { showResult(job); return; }
  if (final) return;
  pollTimer = setTimeout(async () => {
    const r = await api(job.links.self);
    if (r.status === 200 && currentJob && currentJob.id === job.id) trackJob(r.body);
  }, 250);
}
async function cancelJob() {
  if (!currentJob) return;
  const r = await api(currentJob.links.self, { method: "DELETE" });
  if (r.status >= 400) { $("run-status").textContent = "cancel: " + errorText(r); return; }
  const j = await api(currentJob.links.self);
  if (j.status === 200) trackJob(j.body);
}

/* ---------- plots ---------- */
const COLORS = ["#1f5f99", "#c0392b", "#2e8b57", "#8e44ad", "#d68910", "#17a2b8", "#6d4c41", "#e91e63", "#546e7a", "#7cb342"];
function plotBox(area, title) {
  const fig = el("figure", { class: "plot" });
  const cap = el("figcaption", {}, el("span", { text: title }));
  fig.append(cap);
  area.append(fig);
  return { fig, cap };
}
// The PNG: white background, the title above, the legend (label, colour) below the plot.
function pngButton(cap, canvasGetter, name, legend) {
  cap.append(el("button", { type: "button", class: "small secondary png", text: "PNG", "aria-label": "download " + name + " as PNG",
    onclick: () => {
      const src = canvasGetter();
      const items = legend ? legend() : [];
      const perRow = Math.max(1, Math.floor(src.width / 190));
      const out = el("canvas", { width: src.width, height: src.height + 28 + 18 * Math.ceil(items.length / perRow) });
      const g = out.getContext("2d");
      g.fillStyle = "#fff"; g.fillRect(0, 0, out.width, out.height);
      g.fillStyle = "#1d232a"; g.font = "bold 14px system-ui, sans-serif"; g.fillText(name, 8, 18);
      g.drawImage(src, 0, 26);
      g.font = "12px system-ui, sans-serif";
      items.forEach(([label, color], i) => {
        const x = 10 + (i % perRow) * 190, y = src.height + 40 + 18 * Math.floor(i / perRow);
        g.fillStyle = color; g.fillRect(x, y - 9, 14, 4);
        g.fillStyle = "#1d232a"; g.fillText(label, x + 20, y - 3);
      });
      const a = el("a", { href: out.toDataURL("image/png"), download: name.replace(/[^\w.-]+/g, "_") + ".png" });
      document.body.append(a); a.click(); a.remove();
    } }));
}
// x: array, series: [{label, data}], opt: {xlabel, ylabel, logx, logy, width, height, bands}
function linePlot(area, title, x, series, opt) {
  opt = opt || {};
  const { fig, cap } = plotBox(area, title);
  const holder = el("div", { class: "uplot-holder" });
  fig.append(holder);
  if (typeof uPlot === "undefined") { holder.append(el("p", { class: "error", text: "charting library not loaded" })); return null; }
  const clean = (a, log) => a.map((v) => (typeof v !== "number" || !isFinite(v) || (log && v <= 0) ? null : v));
  const data = [clean(x, opt.logx), ...series.map((s) => clean(s.data, opt.logy))];
  // opt.depth: x is depth along the string, drawn downwards (x vertical, top at 0)
  const tick = (log) => (uu, splits) => splits.map((v) => (v === null ? "" : log && v > 0 && Math.abs(Math.log10(v)) >= 3 ? v.toExponential(0).replace("+", "") : fmt(v, 4)));
  const ax = { stroke: "#333", grid: { stroke: "#e4e7ea" } };
  const u = new uPlot({
    width: opt.width || (opt.depth ? 540 : Math.min(760, Math.max(320, area.clientWidth - 20))), height: opt.height || (opt.depth ? 520 : 300),
    scales: { x: { time: false, distr: opt.logx ? 3 : 1, ori: opt.depth ? 1 : 0, dir: opt.depth ? -1 : 1,
      range: opt.logx ? (uu, mn, mx) => [mn, mx] : undefined },
      y: { distr: opt.logy ? 3 : 1, range: opt.yrange, ori: opt.depth ? 0 : 1 } },
    axes: [{ ...ax, values: tick(opt.logx), label: opt.xlabel, side: opt.depth ? 3 : 2, size: opt.depth ? 70 : 50 },
      { ...ax, values: tick(opt.logy), label: opt.ylabel, side: opt.depth ? 0 : 3, size: opt.depth ? 50 : 70 }],
    series: [{ label: opt.xlabel || "x" }, ...series.map((s, i) => ({ label: s.label, stroke: s.color || COLORS[i % COLORS.length],
      width: 1.5, dash: s.dash, points: { show: !!s.points }, spanGaps: false }))],
    legend: { show: series.length > 0, live: false },
    hooks: opt.bands ? { drawClear: [(uu) => drawBands(uu, opt.bands)] } : {},
  }, data, holder);
  fig.dataset.series = String(series.length);
  pngButton(cap, () => u.ctx.canvas, title, () => u.series.slice(1).map((x) => [x.label, typeof x.stroke === "function" ? x.stroke(u, 1) : x.stroke]));
  return u;
}
function drawBands(u, bands) {
  const ctx = u.ctx;
  ctx.save();
  ctx.fillStyle = "rgba(192,57,43,0.13)";
  for (const [a, b] of bands) {
    const x0 = u.valToPos(a, "x", true), x1 = u.valToPos(b, "x", true);
    ctx.fillRect(Math.min(x0, x1), u.bbox.top, Math.abs(x1 - x0), u.bbox.height);
  }
  ctx.restore();
}
// x-y orbits on a plain canvas with equal axes (uPlot wants sorted x).
function orbitPlot(area, title, paths, unitScale, unitName) {
  const { fig, cap } = plotBox(area, title);
  const W = 360, H = 360, pad = 44;
  const c = el("canvas", { width: W, height: H, role: "img", "aria-label": title });
  fig.append(c);
  const ctx = c.getContext("2d");
  let m = 0;
  for (const p of paths) for (let i = 0; i < p.x.length; i++) m = Math.max(m, Math.abs(p.x[i]), Math.abs(p.y[i]));
  if (p0(paths) && p0(paths).circle) m = Math.max(m, p0(paths).circle);
  m = m * 1.08 || 1;
  const sx = (W - 2 * pad) / (2 * m);
  const X = (v) => W / 2 + v * sx, Y = (v) => H / 2 - v * sx;
  ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, W, H);
  ctx.strokeStyle = "#e4e7ea"; ctx.lineWidth = 1;
  ctx.strokeRect(pad, pad, W - 2 * pad, H - 2 * pad);
  ctx.beginPath(); ctx.moveTo(W / 2, pad); ctx.lineTo(W / 2, H - pad); ctx.moveTo(pad, H / 2); ctx.lineTo(W - pad, H / 2); ctx.stroke();
  ctx.fillStyle = "#333"; ctx.font = "11px system-ui, sans-serif"; ctx.textAlign = "center";
  ctx.fillText(fmt(-m * unitScale, 3), pad, H - pad + 14); ctx.fillText(fmt(m * unitScale, 3), W - pad, H - pad + 14);
  ctx.fillText("x (" + unitName + ")", W / 2, H - 8);
  ctx.save(); ctx.translate(12, H / 2); ctx.rotate(-Math.PI / 2); ctx.fillText("y (" + unitName + ")", 0, 0); ctx.restore();
  paths.forEach((p, k) => {
    if (p.circle) { ctx.strokeStyle = "#999"; ctx.setLineDash([4, 3]); ctx.beginPath(); ctx.arc(X(0), Y(0), p.circle * sx, 0, 2 * Math.PI); ctx.stroke(); ctx.setLineDash([]); }
    ctx.strokeStyle = p.color || COLORS[k % COLORS.length]; ctx.lineWidth = 1.2; ctx.beginPath();
    for (let i = 0; i < p.x.length; i++) (i ? ctx.lineTo : ctx.moveTo).call(ctx, X(p.x[i]), Y(p.y[i]));
    ctx.stroke();
  });
  let ly = pad - 26;
  paths.forEach((p, k) => { if (!p.label) return; ctx.fillStyle = p.color || COLORS[k % COLORS.length]; ctx.textAlign = "left"; ctx.fillText(p.label, pad + (k % 2) * 150, ly + 12 * Math.floor(k / 2)); });
  pngButton(cap, () => c, title);
  return c;
}
const p0 = (a) => a[0];

// Result scalars named with their SI unit (DESIGN 5.1: whirl_radius_m, wob_n, mass_kg) are
// shown in the chosen unit system.
function kvConvert(k, v) {
  const m = typeof v === "number" ? /^(.+)_(m|n|kg)$/.exec(k) : null;
  if (!m) return [k, v];
  const q = m[2] === "n" ? "force" : m[2] === "kg" ? "mass" : Math.abs(v) < 1 ? "diameter" : "length";
  return [m[1] + " (" + dispUnit(q) + ")", toDisp(v, q)];
}
function kvTable(area, rows, caption) {
  const t = el("table", { class: "kv" });
  if (caption) t.append(el("caption", { text: caption }));
  for (const [k, v] of rows.map(([a, b]) => kvConvert(a, b))) t.append(el("tr", {}, el("th", { scope: "row", text: k }), el("td", { text: typeof v === "number" ? fmt(v, 6) : typeof v === "object" ? JSON.stringify(v) : String(v) })));
  area.append(t);
  return t;
}
function scalarsOf(obj) { return Object.entries(obj || {}).filter(([, v]) => v === null || typeof v !== "object"); }
const forceU = () => dispUnit("force"), lenU = () => dispUnit("length");
const fDisp = (n) => toDisp(n, "force");

// complex FFT (radix 2, in place) for spectra of hole-centre trajectories
function fft(re, im) {
  const n = re.length;
  for (let i = 1, j = 0; i < n; i++) {
    let bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) { [re[i], re[j]] = [re[j], re[i]]; [im[i], im[j]] = [im[j], im[i]]; }
  }
  for (let len = 2; len <= n; len <<= 1) {
    const ang = -2 * Math.PI / len;
    for (let i = 0; i < n; i += len) for (let k = 0; k < len / 2; k++) {
      const wr = Math.cos(ang * k), wi = Math.sin(ang * k);
      const ar = re[i + k + len / 2], ai = im[i + k + len / 2];
      const tr = ar * wr - ai * wi, ti = ar * wi + ai * wr;
      re[i + k + len / 2] = re[i + k] - tr; im[i + k + len / 2] = im[i + k] - ti;
      re[i + k] += tr; im[i + k] += ti;
    }
  }
}
// Resample (t, x, y) to 2^k uniform points and return the two-sided spectrum of x + i y:
// positive frequencies are forward whirl, negative backward.
function orbitSpectrum(t, x, y) {
  const n0 = t.length;
  if (n0 < 8) return null;
  let n = 1; while (n < n0 && n < 8192) n <<= 1;
  const t0 = t[0], dt = (t[n0 - 1] - t0) / (n - 1);
  const re = new Array(n), im = new Array(n);
  let j = 0;
  for (let i = 0; i < n; i++) {
    const ti = t0 + i * dt;
    while (j < n0 - 2 && t[j + 1] < ti) j++;
    const w = (ti - t[j]) / ((t[j + 1] - t[j]) || 1);
    const hann = 0.5 - 0.5 * Math.cos(2 * Math.PI * i / (n - 1));
    re[i] = (x[j] + w * (x[j + 1] - x[j])) * hann; im[i] = (y[j] + w * (y[j + 1] - y[j])) * hann;
  }
  fft(re, im);
  const f = [], a = [];
  for (let k = -n / 2 + 1; k < n / 2; k++) {
    const i = (k + n) % n;
    f.push(k / (n * dt)); a.push(2 * Math.hypot(re[i], im[i]) / n);
  }
  return { f, a };
}
// Whirl speed over time: derivative of the unwrapped angle of the hole-centre position.
function whirlSpeed(t, x, y) {
  const ts = [], ws = [];
  let prev = null, acc = 0;
  const ang = [];
  for (let i = 0; i < t.length; i++) {
    const a = Math.atan2(y[i], x[i]);
    if (prev !== null) { let d = a - prev; while (d > Math.PI) d -= 2 * Math.PI; while (d < -Math.PI) d += 2 * Math.PI; acc += d; }
    prev = a; ang.push(acc);
  }
  const step = Math.max(1, Math.floor(t.length / 300));
  for (let i = step; i < t.length; i += step) {
    const dt = t[i] - t[i - step];
    if (dt > 0) { ts.push((t[i] + t[i - step]) / 2); ws.push((ang[i] - ang[i - step]) / (2 * Math.PI * dt)); }
  }
  return { t: ts, w: ws };
}

/* ---------- results, per kind ---------- */
async function showResult(job) {
  const area = $("result-area");
  area.replaceChildren(el("p", { class: "muted", text: "loading the result…" }));
  const r = await api(job.links.result);
  area.replaceChildren();
  if (r.status !== 200) { area.append(el("p", { class: "error", text: errorText(r) })); return; }
  const res = r.body;
  area.dataset.kind = job.kind;
  area.dataset.job = job.id;
  const links = el("p", { class: "downloads" }, el("strong", { text: "Download: " }),
    el("a", { href: job.links.result, download: job.id + ".json", text: "result JSON" }), " · ",
    el("a", { href: job.links.result + "?format=csv", download: job.id + ".csv", text: "CSV" }));
  area.append(links);
  try { (RENDER[job.kind] || renderGeneric)(area, res, job); } catch (e) {
    area.append(el("p", { class: "error", text: "cannot draw this result: " + e.message }));
  }
  const raw = el("details", {}, el("summary", { text: "raw result" }), el("pre", { text: JSON.stringify(res, null, 1).slice(0, 200000) }));
  area.append(raw);
}
function renderModes(area, res, job) {
  const modes = res.modes || [];
  const tors = job.kind === "modal.torsional";
  const t = el("table", { class: "grid modes", id: "modes-table" });
  t.append(el("caption", { text: "Natural frequencies" }));
  t.append(el("thead", {}, el("tr", {}, el("th", { text: "mode" }), el("th", { text: "frequency (Hz)" }), el("th", { text: "rpm" }),
    el("th", { text: tors ? "modal inertia (kg·m²)" : "modal mass (kg)" }), el("th", { text: tors ? "modal stiffness (N·m/rad)" : "modal stiffness (N/m)" }))));
  const tb = el("tbody");
  for (const m of modes) tb.append(el("tr", {}, el("td", { text: m.index }), el("td", { class: "freq", text: m.frequency_hz.toFixed(3) }),
    el("td", { text: fmt(60 * m.frequency_hz, 5) }), el("td", { text: fmt(m.modal_mass, 5) }), el("td", { text: fmt(m.modal_stiffness, 5) })));
  t.append(tb);
  area.append(t);
  const withShape = modes.filter((m) => m.shape && m.shape.at_m);
  if (withShape.length) {
    const x = withShape[0].shape.at_m.map((v) => toDisp(v, "length"));
    linePlot(area, "Mode shapes along depth", x, withShape.slice(0, 8).map((m) => ({ label: "mode " + m.index + " (" + m.frequency_hz.toFixed(2) + " Hz)",
      data: normShape(m.shape.value) })), { xlabel: "depth (" + lenU() + ")", ylabel: "normalised shape", depth: true });
  }
}
function normShape(v) { const m = Math.max(...v.map(Math.abs)) || 1; return v.map((a) => a / m); }

function renderCampbell(area, res) {
  const curves = res.curves || [];
  if (!curves.length) { renderGeneric(area, res); return; }
  const byRpm = !!curves[0].rpm;
  const x = byRpm ? curves[0].rpm : curves[0].wob_n.map(fDisp);
  const series = curves.map((c) => ({ label: "mode " + c.mode, data: c.frequency_hz }));
  if (!byRpm) { linePlot(area, "Lateral frequencies against WOB", x, series, { xlabel: "WOB (" + forceU() + ")", ylabel: "frequency (Hz)" }); return; }
  const ctl = el("div", { class: "toolbar" });
  const orders = el("input", { type: "text", value: "1, 3", size: 8, "aria-label": "excitation orders" });
  const margin = el("input", { type: "text", value: "10", size: 4, "aria-label": "margin percent" });
  ctl.append(el("label", {}, "excitation orders ", orders), el("label", {}, "margin ± ", margin, " %"));
  area.append(ctl);
  const out = el("div");
  area.append(out);
  const draw = () => {
    out.replaceChildren();
    const ords = orders.value.split(/[ ,]+/).map(Number).filter((v) => v > 0);
    const mg = Math.max(0, Number(margin.value) || 0) / 100;
    const crit = [];
    for (const c of curves) for (const k of ords) {
      for (let i = 0; i + 1 < x.length; i++) {
        const g0 = c.frequency_hz[i] - k * x[i] / 60, g1 = c.frequency_hz[i + 1] - k * x[i + 1] / 60;
        if (g0 === 0 || g0 * g1 < 0) {
          const rc = x[i] + (x[i + 1] - x[i]) * (g0 / (g0 - g1));
          crit.push({ rpm: rc, mode: c.mode, order: k });
        }
      }
    }
    // crossings of modes at the same rpm (a forward/backward pair at low speed) listed once
    crit.sort((a, b) => a.rpm - b.rpm);
    for (let i = crit.length - 1; i > 0; i--)
      if (crit[i].order === crit[i - 1].order && Math.abs(crit[i].rpm - crit[i - 1].rpm) <= 2e-3 * Math.abs(crit[i].rpm)) {
        crit[i - 1].mode = crit[i - 1].mode + "," + crit[i].mode;
        crit.splice(i, 1);
      }
    const bands = crit.map((c) => [c.rpm * (1 - mg), c.rpm * (1 + mg)]);
    const exc = ords.map((k) => ({ label: k + "× rpm", data: x.map((r) => k * r / 60), dash: [6, 4], color: "#888" }));
    // the modes set the frequency range; the excitation lines are cut at its top
    let fmax = 0;
    for (const c of curves) for (const v of c.frequency_hz) if (isFinite(v)) fmax = Math.max(fmax, v);
    linePlot(out, "Campbell diagram", x, [...series, ...exc], { xlabel: "rotation speed (rpm)", ylabel: "frequency (Hz)", bands, yrange: [0, 1.15 * fmax || 1] });
    safeWindow(out, x[0], x[x.length - 1], bands, crit);
  };
  orders.addEventListener("change", draw);
  margin.addEventListener("change", draw);
  draw();
}
function safeWindow(area, lo, hi, bands, crit) {
  const { fig, cap } = plotBox(area, "Safe rpm windows");
  const W = 760, H = 70, pad = 40;
  const c = el("canvas", { width: W, height: H, role: "img", "aria-label": "safe rpm window chart" });
  fig.append(c);
  const ctx = c.getContext("2d");
  const X = (r) => pad + (r - lo) / ((hi - lo) || 1) * (W - 2 * pad);
  ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, W, H);
  ctx.fillStyle = "#cfe8d5"; ctx.fillRect(X(lo), 12, X(hi) - X(lo), 26);
  ctx.fillStyle = "#e7a59d";
  for (const [a, b] of bands) { const x0 = X(Math.max(lo, a)), x1 = X(Math.min(hi, b)); if (x1 > x0) ctx.fillRect(x0, 12, x1 - x0, 26); }
  ctx.fillStyle = "#333"; ctx.font = "11px system-ui, sans-serif"; ctx.textAlign = "center";
  const step = niceStep((hi - lo) / 8);
  for (let r = Math.ceil(lo / step) * step; r <= hi + 1e-9; r += step) { ctx.fillRect(X(r), 38, 1, 4); ctx.fillText(fmt(r, 4), X(r), 54); }
  ctx.fillText("rpm (green: safe, red: within the margin of a mode crossing)", W / 2, H - 2);
  pngButton(cap, () => c, "safe rpm windows");
  // safe intervals as text
  const merged = bands.map((b) => [Math.max(lo, b[0]), Math.min(hi, b[1])]).filter((b) => b[1] > b[0]).sort((a, b) => a[0] - b[0]);
  const safe = [];
  let s = lo;
  for (const [a, b] of merged) { if (a > s) safe.push([s, a]); s = Math.max(s, b); }
  if (s < hi) safe.push([s, hi]);
  area.append(el("p", { class: "safe-list", text: "Safe rpm: " + (safe.map(([a, b]) => fmt(a, 4) + "–" + fmt(b, 4)).join(", ") || "none") +
    ". Critical: " + (crit.map((k) => fmt(k.rpm, 4) + " (mode" + (String(k.mode).includes(",") ? "s " : " ") + k.mode + ", " + k.order + "×)").join(", ") || "none") + "." }));
}
function renderBuckling(area, res) {
  const loads = res.critical_loads || [];
  const wob = el("input", { type: "text", size: 8, "aria-label": "planned WOB in " + forceU(), value: loads.length ? fmt(fDisp(loads[0].load_n) * 0.5, 3) : "" });
  const t = el("table", { class: "grid" });
  const fill = () => {
    t.replaceChildren(el("caption", { text: "Critical loads against the planned WOB" }),
      el("thead", {}, el("tr", {}, el("th", { text: "mode" }), el("th", { text: "critical load (" + forceU() + ")" }), el("th", { text: "WOB / critical" }))));
    const w = Number(wob.value);
    for (const l of loads) {
      const ratio = w / fDisp(l.load_n);
      t.append(el("tr", { class: ratio >= 1 ? "bad" : "" }, el("td", { text: l.index }), el("td", { text: fmt(fDisp(l.load_n), 5) }),
        el("td", { text: isFinite(ratio) ? fmt(ratio, 3) + (ratio >= 1 ? " buckled" : "") : "" })));
    }
  };
  wob.addEventListener("input", fill);
  area.append(el("label", { class: "field" }, el("span", { class: "lbl", text: "planned WOB" }), wob, el("span", { class: "unit", text: forceU() })), t);
  fill();
  const withShape = loads.filter((l) => l.shape && l.shape.at_m);
  if (withShape.length)
    linePlot(area, "Buckling shapes along depth", withShape[0].shape.at_m.map((v) => toDisp(v, "length")),
      withShape.map((l) => ({ label: "load " + l.index + " (" + fmt(fDisp(l.load_n), 4) + " " + forceU() + ")", data: normShape(l.shape.value) })),
      { xlabel: "depth (" + lenU() + ")", ylabel: "normalised shape", depth: true });
  if (loads.length)
    linePlot(area, "Critical loads", loads.map((l) => l.index), [{ label: "critical load (" + forceU() + ")", data: loads.map((l) => fDisp(l.load_n)), points: true }],
      { xlabel: "mode", ylabel: forceU() });
}
function renderFreqResp(area, res) {
  kvTable(area, scalarsOf(res));
  linePlot(area, "Transfer function magnitude", res.frequency_hz, [{ label: "|H|", data: res.magnitude }], { xlabel: "frequency (Hz)", ylabel: "magnitude" + (res.units && res.units.magnitude ? " (" + res.units.magnitude + ")" : ""), logx: true, logy: true });
  if (res.phase_rad) linePlot(area, "Transfer function phase", res.frequency_hz, [{ label: "phase (deg)", data: res.phase_rad.map((p) => p * 180 / Math.PI) }], { xlabel: "frequency (Hz)", ylabel: "phase (deg)", logx: true });
}
function renderTimeResp(area, res) {
  kvTable(area, scalarsOf(res));
  linePlot(area, "Time response", res.time_s, [{ label: "value", data: res.value }], { xlabel: "time (s)", ylabel: "value (SI)" });
}
function renderShock(area, res) {
  const cases = res.cases || [];
  kvTable(area, scalarsOf(res));
  if (!cases.length) return;
  // the operating excitation band (order x rpm range) shaded
  const bands = Array.isArray(res.band_hz) && res.band_hz.length === 2 ? [res.band_hz] : null;
  if (bands) area.append(el("p", { class: "muted", text: "Shaded: the operating excitation band " + fmt(res.band_hz[0], 4) + "–" + fmt(res.band_hz[1], 4) + " Hz." }));
  linePlot(area, "Bit displacement per unit bit force", cases[0].frequency_hz, cases.map((c) => ({ label: c.name, data: c.bit_displacement })), { xlabel: "frequency (Hz)", ylabel: "m/N", logx: true, logy: true, bands });
  linePlot(area, "Bit force per unit bit displacement", cases[0].frequency_hz, cases.map((c) => ({ label: c.name, data: c.bit_force })), { xlabel: "frequency (Hz)", ylabel: "N/m", logx: true, logy: true, bands });
  nestedTables(area, res);
}
function renderIdSurface(area, res) {
  kvTable(area, scalarsOf(res));
  const t = res.time_s || [];
  const until = typeof res.reliable_until_s === "number" ? res.reliable_until_s : Infinity;
  const bands = until < t[t.length - 1] ? [[until, t[t.length - 1]]] : null;
  if (bands) area.append(el("p", { class: "muted", text: "Shaded: after " + fmt(until, 4) + " s the identification is not reliable (end of the record)." }));
  // y range from the 0.5 % and 99.5 % quantiles of the reliable part: the FFT-based
  // identification rings at the ends of a record, which would flatten the rest
  const range = (a) => {
    const v = a.filter((x, i) => t[i] <= until && isFinite(x)).sort((p, q) => p - q);
    if (!v.length) return undefined;
    const lo = v[Math.floor(0.005 * (v.length - 1))], hi = v[Math.ceil(0.995 * (v.length - 1))];
    const pad = (hi - lo) * 0.15 || Math.abs(hi) * 0.1 || 1;
    return [lo - pad, hi + pad];
  };
  const f = (res.bit_force || []).map(fDisp);
  const tors = res.field === "torsional";
  linePlot(area, tors ? "Identified bit torque (SI)" : "Identified bit force", t, [{ label: tors ? "bit torque (N·m)" : "bit force (" + forceU() + ")", data: tors ? res.bit_force || [] : f }],
    { xlabel: "time (s)", ylabel: tors ? "N·m" : forceU(), bands, yrange: range(tors ? res.bit_force || [] : f) });
  const du = unitSystem === "si" ? "mm" : "in";
  const d = (res.bit_displacement || []).map((v) => (tors ? v : v / UNITS[du][1]));
  linePlot(area, tors ? "Identified bit angle" : "Identified bit displacement", t, [{ label: tors ? "bit angle (rad)" : "bit displacement (" + du + ")", data: d }],
    { xlabel: "time (s)", ylabel: tors ? "rad" : du, bands, yrange: range(d) });
}
function renderWhirlSim(area, sim, title, radius) {
  if (!sim || !sim.time_s) return;
  kvTable(area, scalarsOf(sim), title);
  const du = unitSystem === "si" ? "mm" : "in";
  const s = 1 / UNITS[du][1];
  const w0 = typeof sim.window_start_s === "number" ? sim.time_s.findIndex((v) => v >= sim.window_start_s) : -1;
  const paths = [{ x: sim.x_m, y: sim.y_m, label: w0 > 0 ? "transient" : "bit centre", circle: radius, color: w0 > 0 ? "#b8c4cf" : null }];
  if (w0 > 0) paths.push({ x: sim.x_m.slice(w0), y: sim.y_m.slice(w0), label: "steady (from " + fmt(sim.window_start_s, 3) + " s)", color: COLORS[0] });
  orbitPlot(area, "Whirl orbit (" + title + ")", paths, s, du);
  linePlot(area, "Hole-centre trajectory against time", sim.time_s, [{ label: "x (" + du + ")", data: sim.x_m.map((v) => v * s) }, { label: "y (" + du + ")", data: sim.y_m.map((v) => v * s) }], { xlabel: "time (s)", ylabel: du });
  const ws = whirlSpeed(sim.time_s, sim.x_m, sim.y_m);
  linePlot(area, "Whirl speed over time", ws.t, [{ label: "whirl speed (Hz), negative backward", data: ws.w }], { xlabel: "time (s)", ylabel: "Hz" });
  // spectrum of the steady part when the result says where it starts
  const from = w0 > 0 ? w0 : 0;
  const sp = orbitSpectrum(sim.time_s.slice(from), sim.x_m.slice(from), sim.y_m.slice(from));
  if (sp) {
    // show the band holding the lines: 1.5 times the highest frequency above 1 % of the peak
    const peak = Math.max(...sp.a);
    let fm = 0;
    sp.f.forEach((f, i) => { if (sp.a[i] > 0.01 * peak) fm = Math.max(fm, Math.abs(f)); });
    fm = Math.min(1.5 * fm || Infinity, sp.f[sp.f.length - 1]);
    const keep = sp.f.map((f) => Math.abs(f) <= fm);
    linePlot(area, "Spectrum of the " + (from ? "steady " : "") + "orbit (x + iy): forward > 0, backward < 0", sp.f.filter((_, i) => keep[i]),
      [{ label: "amplitude (" + du + ")", data: sp.a.filter((_, i) => keep[i]).map((v) => v * s) }], { xlabel: "frequency (Hz)", ylabel: du });
  }
}
function renderWhirlLumped(area, res) {
  if (res.closed_form) kvTable(area, scalarsOf(res.closed_form), "closed form (eq. 5.35-5.40)");
  renderWhirlSim(area, res.simulation, "simulation", res.simulation && res.simulation.clearance_m);
}
function renderWhirlFem(area, res) {
  kvTable(area, scalarsOf(res));
  renderWhirlSim(area, res.simulation || res, "simulation");
}
function renderKinematics(area, res) {
  kvTable(area, scalarsOf(res));
  const du = unitSystem === "si" ? "mm" : "in";
  orbitPlot(area, "Cutter paths on the hole bottom", (res.paths || []).map((p) => ({ x: p.x_m, y: p.y_m, label: "r = " + fmt(p.cutter_radius_m / UNITS[du][1], 4) + " " + du })), 1 / UNITS[du][1], du);
}
// identify.whirl: the estimates, the hole-centre orbit in the bit frame (with its time
// average), the spectrum, and the estimates window by window.
function renderIdWhirl(area, res) {
  kvTable(area, scalarsOf(res));
  const du = unitSystem === "si" ? "mm" : "in";
  const s = 1 / UNITS[du][1];
  const hc = res.hole_centre, ta = res.time_average;
  const paths = [];
  if (hc && Array.isArray(hc.x_m)) paths.push({ x: hc.x_m, y: hc.y_m, label: "hole centre", color: "#b8c4cf" });
  if (ta && Array.isArray(ta.x_m)) paths.push({ x: ta.x_m, y: ta.y_m, label: "average of " + (ta.periods || "?") + " periods", color: COLORS[0] });
  if (paths.length) orbitPlot(area, "Hole centre seen from the bit", paths, s, du);
  const sp = res.spectrum;
  if (sp && Array.isArray(sp.frequency_hz) && Array.isArray(sp.psd)) {
    // the band holding the lines: 1.5 times the highest frequency above 1 % of the peak, and
    // at least twice the hitting frequency
    const peak = Math.max(...sp.psd.filter((v) => typeof v === "number" && isFinite(v)));
    let fm = 2 * (sp.hitting_frequency_hz || 0);
    sp.frequency_hz.forEach((f, i) => { if (sp.psd[i] > 0.01 * peak) fm = Math.max(fm, 1.5 * f); });
    const keep = sp.frequency_hz.map((f) => !(fm > 0) || f <= fm);
    linePlot(area, "Spectrum: " + (sp.of || "psd"), sp.frequency_hz.filter((_, i) => keep[i]),
      [{ label: "psd" + (sp.hitting_frequency_hz ? ", hitting at " + fmt(sp.hitting_frequency_hz, 4) + " Hz" : ""), data: sp.psd.filter((_, i) => keep[i]) }],
      { xlabel: "frequency (Hz)", ylabel: "psd" });
  }
  const w = res.windows;
  if (Array.isArray(w) && w.length) {
    linePlot(area, "Whirl speed and rotation speed by window", w.map((x) => (x.t_start_s + x.t_end_s) / 2),
      [{ label: "whirl speed (Hz)", data: w.map((x) => x.whirl_speed_hz), points: true }, { label: "rotation speed (Hz)", data: w.map((x) => x.rotation_speed_hz), points: true }],
      { xlabel: "time (s)", ylabel: "Hz" });
  }
}
function nestedTables(area, obj, prefix) {
  for (const [k, v] of Object.entries(obj || {})) {
    if (!v || typeof v !== "object" || Array.isArray(v)) continue;
    const name = (prefix ? prefix + "." : "") + k;
    if (scalarsOf(v).length) kvTable(area, scalarsOf(v), name);
    if (!prefix) nestedTables(area, v, name);
  }
}
function renderGeneric(area, res) {
  kvTable(area, scalarsOf(res));
  nestedTables(area, res);
}
const RENDER = {
  "modal.axial": renderModes, "modal.torsional": renderModes, "modal.lateral": renderModes, "campbell.lateral": renderCampbell,
  buckling: renderBuckling, "response.frequency": renderFreqResp, "response.time": renderTimeResp, shock_absorber: renderShock,
  "identify.surface": renderIdSurface, "whirl.lumped": renderWhirlLumped, "whirl.fem": renderWhirlFem,
  "whirl.kinematics": renderKinematics, "identify.whirl": renderIdWhirl,
};

/* ---------- logs ---------- */
let lastUpload = null;
function uploadLog(file) {
  const prog = $("upload-progress"), st = $("upload-status");
  prog.hidden = false; prog.value = 0;
  st.className = ""; st.textContent = "uploading " + file.name + "…";
  // the previous log's mapping is gone until this one is previewed (data-upload marks that)
  delete st.dataset.upload;
  $("log-mapping").replaceChildren();
  const head = file.slice(0, 65536).text();
  const xhr = new XMLHttpRequest();
  xhr.open("POST", "/api/v1/uploads");
  if (apiKey()) xhr.setRequestHeader("Authorization", "Bearer " + apiKey());
  xhr.setRequestHeader("Content-Type", /\.las$/i.test(file.name) ? "text/plain" : "text/csv");
  xhr.upload.onprogress = (e) => { if (e.lengthComputable) prog.value = e.loaded / e.total; };
  xhr.onload = async () => {
    let body = null;
    try { body = JSON.parse(xhr.responseText); } catch (e) { /* not JSON */ }
    if (xhr.status !== 201 && xhr.status !== 200) { st.className = "error"; st.textContent = "upload failed: " + errorText({ status: xhr.status, body }); return; }
    prog.value = 1;
    lastUpload = body;
    st.className = "status-succeeded";
    st.textContent = "uploaded " + file.name + ": " + body.format + ", " + body.rows + " rows, id " + body.id;
    previewLog(body, await head);
    renderMapping();
    st.dataset.upload = body.id;
  };
  xhr.onerror = () => { st.className = "error"; st.textContent = "upload failed: network error"; };
  xhr.send(file);
}
function previewLog(up, text) {
  const box = $("log-preview");
  box.replaceChildren();
  const names = (up.columns || []).map((c) => (typeof c === "string" ? c : c.name));
  const units = (up.columns || []).map((c) => (typeof c === "object" && c.unit ? c.unit : ""));
  let rows = [];
  if (up.format === "csv") {
    rows = text.split(/\r?\n/).filter((l) => l.trim() && !l.startsWith("#")).slice(1, 9).map((l) => l.split(","));
  } else {
    const a = text.split(/\r?\n/); const i = a.findIndex((l) => /^~A/i.test(l));
    if (i >= 0) rows = a.slice(i + 1, i + 9).filter((l) => l.trim()).map((l) => l.trim().split(/\s+/));
  }
  const t = el("table", { class: "grid", id: "log-columns" }, el("caption", { text: "Columns of the log (first rows)" }));
  t.append(el("thead", {}, el("tr", {}, ...names.map((n, i) => el("th", { scope: "col", text: n + (units[i] ? " (" + units[i] + ")" : "") })))));
  const tb = el("tbody");
  for (const r of rows) tb.append(el("tr", {}, ...names.map((n, i) => el("td", { text: r[i] === undefined ? "" : r[i].trim() }))));
  t.append(tb);
  box.append(t);
}
const ROLES = {
  "identify.surface": ["time", "force", "displacement", "acceleration"],
  "identify.whirl": ["time", "ax1", "ax2", "ay"],
};
function renderMapping() {
  const box = $("log-mapping");
  box.replaceChildren();
  if (!lastUpload) return;
  const names = (lastUpload.columns || []).map((c) => (typeof c === "string" ? c : c.name));
  const kindSel = el("select", { id: "map-kind", "aria-label": "identification kind" });
  for (const k of Object.keys(ROLES)) kindSel.append(el("option", { value: k, text: k }));
  const fs = el("fieldset", {}, el("legend", { text: "Map columns to channels" }), el("label", { class: "field" }, el("span", { class: "lbl", text: "kind" }), kindSel));
  const methodSel = el("select", { id: "map-method", "aria-label": "identification method" },
    el("option", { value: "accelerometers", text: "accelerometers" }), el("option", { value: "contact_sensors", text: "contact sensors" }));
  const methodBox = el("label", { class: "field" }, el("span", { class: "lbl", text: "method" }), methodSel);
  fs.append(methodBox);
  const roles = el("div");
  fs.append(roles);
  const contact = () => kindSel.value === "identify.whirl" && methodSel.value === "contact_sensors";
  const fillRoles = () => {
    roles.replaceChildren();
    methodBox.hidden = kindSel.value !== "identify.whirl";
    for (const role of contact() ? ["time"] : ROLES[kindSel.value]) {
      const s = el("select", { id: "map-" + role, "aria-label": "column for " + role });
      s.append(el("option", { value: "", text: "—" }));
      const guess = names.find((n) => n.toLowerCase() === role) || names.find((n) => n.toLowerCase().startsWith(role.slice(0, 3))) || "";
      for (const n of names) s.append(el("option", { value: n, text: n, selected: n === guess }));
      roles.append(el("label", { class: "field" }, el("span", { class: "lbl", text: role }), s));
    }
    if (contact()) fillContact(roles, names);
  };
  kindSel.addEventListener("change", fillRoles);
  methodSel.addEventListener("change", fillRoles);
  fillRoles();
  fs.append(el("button", { type: "button", id: "map-apply", text: "Use in the analysis form", onclick: () => {
    const kind = kindSel.value;
    let cs = null;
    if (contact()) { cs = readContact(); if (!cs) return; }
    $("kind").value = kind;
    buildParamsForm(kind);
    paramsState.upload = lastUpload.id;
    const ch = { ...(paramsState.channels || {}) };
    if (cs) {
      // the example is of the accelerometer method: drop its roles and radius
      for (const r of ["ax1", "ax2", "ay", "units"]) delete ch[r];
      delete paramsState.accelerometer_radius;
      paramsState.method = "contact_sensors";
      ch.sensors = cs.sensors;
      paramsState.bit_radius = cs.bit_radius;
      if (cs.rotation_speed) paramsState.rotation_speed = cs.rotation_speed; else delete paramsState.rotation_speed;
      if (cs.calibration) paramsState.calibration = cs.calibration; else delete paramsState.calibration;
    } else if (kind === "identify.whirl") { paramsState.method = "accelerometers"; delete ch.sensors; }
    for (const role of contact() ? ["time"] : ROLES[kind]) { const v = $("map-" + role).value; if (v) ch[role] = v; else delete ch[role]; }
    // units the example assumed for columns that are not mapped make no sense: keep only mapped roles
    if (ch.units) for (const r of Object.keys(ch.units)) if (!ch[r]) delete ch.units[r];
    if (ch.units && Object.keys(ch.units).length === 0) delete ch.units;
    paramsState.channels = ch;
    const form = $("params-form"); form.replaceChildren();
    paramQFields = [];
    const fs2 = el("fieldset", {}, el("legend", { text: "Parameters of " + kind }));
    addSchemaFields(fs2, kindByName(kind).params_schema || {}, paramsState, "params");
    form.append(fs2);
    showView("analysis");
  } }));
  box.append(fs);
}

// Contact sensors of identify.whirl (DESIGN 5.5, eq. 7.23): any number >= 3 of columns with
// their angles in the bit frame, the bit radius and an optional calibration table (sensor
// output against gauge-to-wall distance) when the columns are raw outputs.
function fillContact(box, names) {
  const tsel = box.querySelector("#map-time");
  const timeCol = (tsel && tsel.value) || "";
  const guess = names.filter((n) => n !== timeCol);
  const list = el("div", { id: "map-sensors" });
  const addRow = (col, angle) => {
    const i = list.children.length;
    const s = el("select", { class: "map-sensor", "aria-label": "column of sensor " + (i + 1) });
    s.append(el("option", { value: "", text: "—" }));
    for (const n of names) s.append(el("option", { value: n, text: n, selected: n === col }));
    const a = el("input", { type: "text", class: "map-angle", size: 7, inputmode: "decimal", value: angle === undefined ? "" : fmt(angle, 6),
      "aria-label": "angle of sensor " + (i + 1) });
    const row = el("div", { class: "field sensor-row" }, el("span", { class: "lbl", text: "sensor " + (i + 1) }), s,
      el("span", { class: "lbl", text: " angle" }), a, el("span", { class: "unit", text: "deg" }),
      el("button", { type: "button", class: "small secondary", text: "×", "aria-label": "remove sensor " + (i + 1), onclick: () => row.remove() }));
    list.append(row);
  };
  guess.forEach((n, i) => addRow(n, (360 * i) / guess.length));
  while (list.children.length < 3) addRow("", undefined);
  const small = "p_small";
  const inp = (id, label, q, hint) => el("label", { class: "field" }, el("span", { class: "lbl", text: label }),
    el("input", { type: "text", id, size: 12, "aria-label": label }), q ? el("span", { class: "unit", "data-q": q, text: dispUnit(q) }) : null,
    hint ? el("span", { class: "hint", text: hint }) : null);
  box.append(el("p", { class: "hint", text: "Contact sensors (at least 3): column and angle in the bit frame; the guess spaces them evenly." }), list,
    el("div", {}, el("button", { type: "button", id: "map-add-sensor", class: "secondary small", text: "Add sensor", onclick: () => addRow("", undefined) })),
    inp("map-bit-radius", "bit_radius *", small), inp("map-rotation-speed", "rotation_speed", "p_rpm", "optional"),
    inp("map-cal-output", "calibration output", null, "optional: sensor outputs, comma separated, strictly monotonic"),
    inp("map-cal-distance", "calibration distance", small, "the gauge-to-wall distances of those outputs"));
}
// The contact-sensor mapping as params pieces, or null with the faulty field marked.
function readContact() {
  clearAllErrors();
  const sensors = [];
  for (const row of document.querySelectorAll("#map-sensors .sensor-row")) {
    const col = row.querySelector(".map-sensor").value, a = row.querySelector(".map-angle");
    if (!col && !a.value.trim()) continue;
    if (!col) { showFieldError(a, "choose the sensor's column"); return null; }
    const r = parseQuantity(a.value, "p_angle");
    if (r.error || r.si === null) { showFieldError(a, r.error || "an angle is needed"); return null; }
    sensors.push({ column: col, angle: qString(r.si, "p_angle") });
  }
  if (sensors.length < 3) { showFieldError($("map-add-sensor"), "at least 3 sensors are needed"); return null; }
  const quantity = (id, q, required) => {
    const i = $(id), r = parseQuantity(i.value, q);
    if (r.error) { showFieldError(i, r.error); return undefined; }
    if (r.si === null) { if (required) showFieldError(i, "required"); return required ? undefined : null; }
    return qString(r.si, q);
  };
  const bit_radius = quantity("map-bit-radius", "p_small", true);
  if (bit_radius === undefined) return null;
  const rotation_speed = quantity("map-rotation-speed", "p_rpm", false);
  if (rotation_speed === undefined) return null;
  let calibration = null;
  const co = $("map-cal-output"), cd = $("map-cal-distance");
  const list = (t) => t.split(/[,;\s]+/).filter((x) => x !== "");
  if (co.value.trim() || cd.value.trim()) {
    const out = list(co.value).map(Number);
    if (out.length < 2 || out.some((x) => !isFinite(x))) { showFieldError(co, "at least 2 numbers are needed"); return null; }
    // distances: numbers in the shown unit, or one unit after the list ("0, 4, 8 mm")
    let txt = cd.value.trim(), unit = null;
    const m = /^(.*?)\s*([A-Za-z][\w*/]*)$/.exec(txt);
    if (m && UNITS[m[2]]) { txt = m[1]; unit = m[2]; }
    const ds = list(txt).map((x) => parseQuantity(x + (unit ? " " + unit : ""), "p_small"));
    if (ds.length !== out.length || ds.some((r) => r.error || r.si === null)) { showFieldError(cd, "one distance per output is needed"); return null; }
    calibration = { output: out, distance: ds.map((r) => qString(r.si, "p_small")) };
  }
  return { sensors, bit_radius, rotation_speed, calibration };
}

/* ---------- history ---------- */
let histNext = null;
async function loadHistory(before) {
  const q = new URLSearchParams({ limit: "25" });
  if ($("hist-kind").value) q.set("kind", $("hist-kind").value);
  if ($("hist-status").value) q.set("status", $("hist-status").value);
  if (before) q.set("before", before);
  const r = await api("/api/v1/jobs?" + q);
  const tb = $("history").tBodies[0];
  if (!before) tb.replaceChildren();
  if (r.status !== 200) { tb.append(el("tr", {}, el("td", { colspan: 7, class: "error", text: errorText(r) }))); return; }
  for (const j of r.body.jobs || []) {
    const res = el("td");
    if (j.status === "succeeded") {
      res.append(el("button", { type: "button", class: "small", text: "show", onclick: () => { showView("analysis"); $("kind").value = j.kind; trackJob(j); } }), " ",
        el("a", { href: j.links.result, download: j.id + ".json", text: "JSON" }), " ",
        el("a", { href: j.links.result + "?format=csv", download: j.id + ".csv", text: "CSV" }));
    }
    tb.append(el("tr", { "data-job": j.id }, el("td", { text: (j.created_at || "").replace("T", " ").replace(/\.\d+Z$/, "Z") }), el("td", { class: "mono", text: j.id }),
      el("td", { text: j.kind }), el("td", { text: j.label || "" }),
      el("td", { class: "status-" + j.status }, j.status, hitBadge(j), j.error ? el("span", { class: "muted", text: " " + j.error.message }) : null),
      el("td", {}, el("progress", { max: 1, value: j.progress || 0, "aria-label": "progress of " + j.id })), res));
  }
  histNext = r.body.next || null;
  $("hist-more").hidden = !histNext;
}

function hitBadge(j) {
  const n = typeof j.cache_hits === "number" ? j.cache_hits : cacheHits()[j.id] || (j.cached ? 1 : 0);
  return n ? el("span", { class: "badge", title: "identical requests answered from this stored result", text: "cache hit" + (n > 1 ? " ×" + n : "") }) : null;
}

/* ---------- views, startup ---------- */
function showView(name) {
  for (const v of ["model", "analysis", "logs", "history"]) {
    $("view-" + v).hidden = v !== name;
    $("tab-" + v).setAttribute("aria-selected", String(v === name));
  }
  if (name === "history") loadHistory();
}
function setUnits(sys) {
  // a field still being edited is committed in the unit it was typed in, before the switch
  const act = document.activeElement;
  if (act && act !== $("units") && act.matches("input, textarea")) act.blur();
  unitSystem = sys;
  $("units").value = sys;
  localStorage.setItem("drilldyn.units", sys);
  renderModel();
  convertParamFields();
  // the mapping's fields take a bare number in the shown unit
  for (const u of document.querySelectorAll("#log-mapping .unit[data-q]")) u.textContent = dispUnit(u.dataset.q);
  if (currentJob && currentJob.status === "succeeded") showResult(currentJob);
}
function modelEdited() { const st = $("model-status"); if (!/edited/.test(st.textContent)) st.textContent += (st.textContent ? ", " : "") + "edited"; }
function loadModelObject(m, from) {
  model = normaliseModel(m);
  renderModel();
  $("model-status").textContent = "loaded " + from;
}
async function loadKinds() {
  const r = await api("/api/v1/kinds");
  if (r.status !== 200) { $("kind-summary").textContent = "kinds: " + errorText(r); return; }
  kinds = r.body.kinds || [];
  const ks = $("kind"), ps = $("preset"), hk = $("hist-kind");
  for (const k of kinds) {
    ks.append(el("option", { value: k.kind, text: k.kind }));
    hk.append(el("option", { value: k.kind, text: k.kind }));
    if (k.example && k.example.model) ps.append(el("option", { value: k.kind, text: "example of " + k.kind }));
  }
  buildParamsForm(ks.value);
  if (!model.sections.length && kinds[0] && kinds[0].example && kinds[0].example.model) loadModelObject(kinds[0].example.model, "example of " + kinds[0].kind);
}
async function loadHealth() {
  const r = await api("/api/v1/health");
  const h = $("health");
  if (r.status === 200) {
    const q = r.body.queue || {};
    h.textContent = r.body.status + " · " + r.body.version + " · " + (q.queued || 0) + " queued, " + (q.running || 0) + " running";
  } else h.textContent = "server: " + errorText(r);
  if (r.status === 200 && r.body.static === "incomplete") staticBanner("the server's dashboard files are incomplete");
}

// A dashboard without its chart library must say so rather than draw empty charts.
function staticBanner(why) {
  const b = $("static-banner");
  if (!b || !b.hidden) return;
  b.textContent = "Charts are unavailable: " + why + " (the uPlot files of static/vendor/ are missing). " +
    "Build with `make` or install with `make install`, then restart drilldyn.";
  b.hidden = false;
}

document.addEventListener("DOMContentLoaded", () => {
  const views = ["model", "analysis", "logs", "history"];
  for (const v of views) $("tab-" + v).addEventListener("click", () => showView(v));
  // arrow keys move between the tabs (WAI-ARIA tabs pattern)
  document.querySelector("nav[role=tablist]").addEventListener("keydown", (e) => {
    if (e.key !== "ArrowRight" && e.key !== "ArrowLeft") return;
    const i = views.findIndex((v) => $("tab-" + v).getAttribute("aria-selected") === "true");
    const n = views[(i + (e.key === "ArrowRight" ? 1 : views.length - 1)) % views.length];
    showView(n);
    $("tab-" + n).focus();
  });
  $("units").addEventListener("change", () => setUnits($("units").value));
  unitSystem = localStorage.getItem("drilldyn.units") === "oilfield" ? "oilfield" : "si";
  $("units").value = unitSystem;
  $("preset-load").addEventListener("click", () => { const k = kindByName($("preset").value); if (k) loadModelObject(k.example.model, "example of " + k.kind); });
  $("model-new").addEventListener("click", () => { model = emptyModel(); renderModel(); $("model-status").textContent = "empty model"; });
  $("model-save").addEventListener("click", () => {
    const blob = new Blob([JSON.stringify(modelForRequest(), null, 2)], { type: "application/json" });
    const a = el("a", { href: URL.createObjectURL(blob), download: "drillstring.json" });
    document.body.append(a); a.click(); a.remove();
  });
  $("model-file").addEventListener("change", async (e) => {
    const f = e.target.files[0];
    e.target.value = "";  // choosing the same file again loads it again
    if (!f) return;
    try { const j = JSON.parse(await f.text()); loadModelObject(j.model || j, f.name); } catch (err) { $("model-status").textContent = "not a model: " + err.message; }
  });
  $("kind").addEventListener("change", () => buildParamsForm($("kind").value));
  $("kind-example-model").addEventListener("click", () => { const k = kindByName($("kind").value); if (k && k.example.model) loadModelObject(k.example.model, "example of " + k.kind); });
  $("run").addEventListener("click", runJob);
  $("cancel").addEventListener("click", cancelJob);
  $("log-file").addEventListener("change", (e) => { const f = e.target.files[0]; e.target.value = ""; if (f) uploadLog(f); });
  $("hist-refresh").addEventListener("click", () => loadHistory());
  $("hist-kind").addEventListener("change", () => loadHistory());
  $("hist-status").addEventListener("change", () => loadHistory());
  $("hist-more").addEventListener("click", () => loadHistory(histNext));
  if (typeof uPlot === "undefined") staticBanner("the charting library did not load");
  renderModel();
  loadHealth();
  loadKinds();
});

/* the API key field of the header */
(function keyField() {
  const input = document.getElementById("apikey");
  if (!input) return;
  input.value = apiKey();
  input.addEventListener("change", () => {
    try { localStorage.setItem(KEY_STORE, input.value.trim()); } catch (e) { /* private mode */ }
  });
})();
