// static/js/params.js: the kinds of GET /api/v1/kinds and the params form generated from
// their JSON Schemas. Quantity parameters show the chosen unit system and are sent as
// "<number> <unit>" strings in units the server accepts (GET /api/v1/units).
import { $, el, fmt, clone, clearFieldError, showFieldError } from "./dom.js";
import { dispUnit, parseQuantity, toDisp, qString, siUnit, dimOf, dimsOfUnit } from "./units.js";
import { prune } from "./model.js";
export let kinds = [];
export function setKinds(k) { kinds = k; }
export const kindByName = (n) => kinds.find((k) => k.kind === n);
export let paramsState = {};

export function typesOf(s) { return s && s.type ? (Array.isArray(s.type) ? s.type : [s.type]) : []; }
export function buildParamsForm(kind) {
  const form = $("params-form");
  form.replaceChildren();
  const k = kindByName(kind);
  if (!k) return;
  $("kind-summary").textContent = k.summary;
  const needsModel = !!(k.example && k.example.model);
  $("kind-model-note").textContent = needsModel ? "Runs on the drillstring of the Drillstring view." : "This kind takes no drillstring model.";
  $("kind-example-model").hidden = !needsModel;
  paramsState = clone((k.example && k.example.params) || {});
  resetParamFields();
  const fs = el("fieldset", {}, el("legend", { text: "Parameters of " + kind }));
  addSchemaFields(fs, k.params_schema || {}, paramsState, "params");
  form.append(fs);
}
/* Quantity parameters (DESIGN 5.1). The schema marks a quantity by a type of both number and
 * string (or, for the untyped leaves of some kinds, by a "<number> <unit>" example); its
 * dimension comes from the unit of the example or default, else from the field's name. */
export const PARAM_NAMES = [[/radius|clearance|diameter/, "p_small"], [/length|^at$/, "p_length"], [/rpm|rotation_speed/, "p_rpm"],
  [/frequency|lowpass|resolution|^min$|^max$/, "p_freq"], [/duration|window|^dt$|time/, "p_time"], [/wob|force|load|amplitude/, "p_force"],
  [/stiffness/, "p_stiffness"], [/damping/, "p_damping"], [/mass/, "p_mass"], [/angle|phase/, "p_angle"], [/velocity/, "p_velocity"]];
const PQ_OF_DIM = { force: "p_force", mass: "p_mass", stiffness: "p_stiffness", damping: "p_damping", time: "p_time", angle: "p_angle", velocity: "p_velocity",
  inertia: "inertia", rotational_stiffness: "rot_stiffness", rotational_damping: "rot_damping", torque: "torque" };
export function unitOfString(v) {
  const m = typeof v === "string" ? /^\s*[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?\s*(\S+)\s*$/.exec(v) : null;
  return m && dimsOfUnit(m[1]).length ? m[1] : null;
}
export function paramQty(key, s, value) {
  const types = typesOf(s);
  const typed = types.includes("number") && types.includes("string");
  const u = unitOfString(value) || unitOfString(s.default);
  if (!typed && !(types.length === 0 && u)) return null;
  if (u) {
    const dim = dimsOfUnit(u)[0];
    if (dim === "length") return ["mm", "cm", "in"].includes(u) ? "p_small" : "p_length";
    if (dim === "frequency") return u === "rpm" ? "p_rpm" : "p_freq";
    if (PQ_OF_DIM[dim]) return PQ_OF_DIM[dim];
  }
  // the schema's dimension (x-dimension of /api/v1/kinds) where the name cannot tell
  const xd = s["x-dimension"];
  if (xd === "none") return null; // a dimensionless number (damping_ratio): no unit field
  if (xd && PQ_OF_DIM[xd]) return PQ_OF_DIM[xd];
  for (const [re, q] of PARAM_NAMES) if (re.test(key)) return q;
  return null;
}
// Quantity fields of the params form: converted when the unit switch flips.
let paramQFields = [];
export function resetParamFields() { paramQFields = []; }
export function paramQInput(obj, key, q, path) {
  const f = { obj, key, q, si: null, input: null };
  const v = obj[key];
  if (typeof v === "number") f.si = v;
  else if (typeof v === "string") {
    const base = siUnit(dimOf(q));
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
export function convertParamFields() {
  for (const f of paramQFields) {
    if (!f.input.isConnected) continue;
    const u = document.querySelector('[data-unit-for="' + CSS.escape(f.input.dataset.path) + '"]');
    if (u) u.textContent = dispUnit(f.q);
    if (f.si === null) continue;
    f.obj[f.key] = qString(f.si, f.q);
    f.input.value = fmt(toDisp(f.si, f.q), 6);
  }
}
export function addSchemaFields(parent0, schema, obj, path) {
  const props = schema.properties || {};
  // required fields and those the example fills stay in view; the rest under "more"
  const more = el("details", { class: "more" }, el("summary", { text: "more parameters" }));
  const isSet = (v) => v !== undefined && v !== null && !(typeof v === "object" && !Array.isArray(v) && Object.keys(prune(v) || {}).length === 0);
  const keys = Object.keys(props);
  for (const k of Object.keys(obj)) if (!keys.includes(k)) keys.push(k);
  const req = schema.required || [];
  for (const key of keys) {
    // a key with variants by another field's word (anyOf, each with x-when): the form shows
    // the first; the server checks the one that applies
    const s = (props[key] && props[key].anyOf ? props[key].anyOf[0] : props[key]) || {};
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

