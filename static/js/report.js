// static/js/report.js: the printable report of one job (issue 16): the model's sketch and
// tables, the inputs with their units, the headline and the result drawn by its renderer, on
// a page of its own with a print stylesheet (style.css @media print): the browser's "print to
// PDF" gives the document to hand to a rig.
import { $, el, fmt } from "./dom.js";
import { dispUnit, toDisp, parseQuantity, siUnit, dimOf, unitSystem } from "./units.js";
import { model, setModel, normaliseModel, drawSketch, modelName, SECTION_FIELDS, TOP_AXIAL, TOP_TORS, MUD_FIELDS } from "./model.js";
import { kindByName, paramQty } from "./params.js";
import { headlineOf } from "./headline.js";
import { jobModels } from "./run.js";
import { renderInto } from "./results.js";

// A quantity leaf in the shown unit: SI numbers (the canonical request) and unit strings
// (what this page sends) alike.
function shown(key, schema, v) {
  const q = paramQty(key, schema || {}, v);
  if (!q) return typeof v === "object" ? JSON.stringify(v) : String(v);
  const r = typeof v === "number" ? { si: v } : parseQuantity(String(v), q, siUnit(dimOf(q)));
  return r.error || r.si === null ? String(v) : fmt(toDisp(r.si, q), 6) + " " + dispUnit(q);
}
function paramRows(obj, schema, prefix, rows) {
  for (const [k, v] of Object.entries(obj || {})) {
    const s0 = (schema && schema.properties && schema.properties[k]) || {};
    const s = s0.anyOf ? s0.anyOf[0] : s0; // variants of a key (x-when): the first describes it
    const name = prefix ? prefix + "." + k : k;
    if (v && typeof v === "object" && !Array.isArray(v)) paramRows(v, s, name, rows);
    else if (Array.isArray(v) && v.length && typeof v[0] === "object") v.forEach((x, i) => paramRows(x, (s.items || {}), name + "[" + i + "]", rows));
    else rows.push([name, Array.isArray(v) ? v.map((x) => shown(k, s.items || s, x)).join(", ") : shown(k, s, v)]);
  }
  return rows;
}
function table(caption, head, rows, id) {
  const t = el("table", { class: "grid", id }, el("caption", { text: caption }));
  if (head) t.append(el("thead", {}, el("tr", {}, ...head.map((h) => el("th", { text: h })))));
  const tb = el("tbody");
  for (const r of rows) tb.append(el("tr", {}, ...r.map((c) => el("td", { text: c }))));
  t.append(tb);
  return t;
}
// The model part: sketch (drawn from the job's model, not the page's) and the tables.
function modelPart(m) {
  const part = el("section", { class: "report-model" }, el("h2", { text: "Drillstring" }));
  const saved = model;
  setModel(normaliseModel(m));
  drawSketch();
  const svg = $("sketch").cloneNode(true);
  svg.removeAttribute("id");
  svg.setAttribute("class", "report-sketch");
  const nm = normaliseModel(m);
  setModel(saved);
  drawSketch();
  const du = dispUnit("length"), dd = dispUnit("diameter");
  const secs = (nm.sections || []).map((s, i) => [String(i + 1), s.name || "", ...SECTION_FIELDS.map(([k, q]) => (typeof s[k] === "number" ? fmt(toDisp(s[k], q), 6) : s[k] === undefined ? "" : String(s[k])))]);
  const comps = (nm.components || []).map((c) => [c.type, c.name || "", typeof c.at === "number" ? fmt(toDisp(c.at, "length"), 6) : String(c.at ?? "")]);
  const mat = Object.entries(nm.material || {}).map(([k, v]) => {
    const q = { youngs_modulus: "modulus", shear_modulus: "modulus", density: "density" }[k];
    return [k, q && typeof v === "number" ? fmt(toDisp(v, q), 6) + " " + dispUnit(q) : String(v)];
  });
  // the ends (top and bit), the mud and the damping: each leaf in its unit
  const Q = { "top.axial": TOP_AXIAL, "top.torsional": TOP_TORS, bit: [["mass", "mass"], ["inertia", "inertia"]], mud: MUD_FIELDS.map(([k, q]) => [k, q]),
    damping: [["coefficient", "dist_damping"]] };
  const ends = [];
  const walk = (o, name) => {
    for (const [k, v] of Object.entries(o || {})) {
      const n = name ? name + "." + k : k;
      if (v === undefined || v === null) continue;
      if (v && typeof v === "object" && !Array.isArray(v)) { walk(v, n); continue; }
      const q = ((Q[name] || []).find(([key]) => key === k) || [])[1];
      ends.push([n, q && typeof v === "number" ? fmt(toDisp(v, q), 6) + " " + dispUnit(q) : typeof v === "object" ? JSON.stringify(v) : String(v)]);
    }
  };
  walk({ top: nm.top, bit: nm.bit, mud: nm.mud, damping: nm.damping }, "");
  const tables = el("div", { class: "report-tables" },
    table("Sections, top to bit", ["#", "name", "length (" + du + ")", "OD (" + dd + ")", "ID (" + dd + ")"], secs, "report-sections"),
    comps.length ? table("Components", ["type", "name", "at (" + du + " from the top)"], comps) : el("span"),
    mat.length ? table("Material", null, mat) : el("span"),
    ends.length ? table("Ends, mud and damping", null, ends, "report-ends") : el("span"));
  part.append(el("div", { class: "report-model-grid" }, el("figure", { class: "sketch" }, el("figcaption", { text: "to scale along depth, diameters exaggerated" }), svg), tables));
  return part;
}

export function openReport(job, res, request) {
  const rep = $("report");
  const req = request || {};
  const k = kindByName(job.kind) || {};
  document.body.classList.add("report-mode");
  rep.hidden = false;
  const bar = el("div", { class: "toolbar no-print" },
    el("button", { type: "button", id: "report-print", text: "Print / save as PDF", onclick: () => window.print() }),
    el("button", { type: "button", class: "secondary", id: "report-close", text: "Close the report", onclick: closeReport }));
  const name = jobModels()[job.id] || modelName();
  const meta = [["job", job.id], ["kind", job.kind + (k.summary ? ": " + k.summary : "")], ["label", job.label || ""], ["model", name],
    ["created", job.created_at || ""], ["finished", job.finished_at || ""], ["units", unitSystem === "si" ? "SI" : "oilfield"], ["headline", headlineOf(job.kind, res)]];
  rep.replaceChildren(bar, el("h1", { text: "drilldyn report: " + job.kind + (job.label ? " — " + job.label : "") }),
    table("Job", null, meta.filter(([, v]) => v), "report-meta"));
  if (req.model && req.model.sections) rep.append(modelPart(req.model));
  else if (k.example && k.example.model) rep.append(el("p", { class: "note", text: "The job's model is not known to this page (neither sent from it nor given by the server's /request)." }));
  const pr = paramRows(req.params || {}, k.params_schema || {}, "", []);
  rep.append(el("section", {}, el("h2", { text: "Inputs" }), pr.length ? table("Parameters (" + (unitSystem === "si" ? "SI" : "oilfield") + " units)", ["parameter", "value"], pr, "report-params")
    : el("p", { class: "note", text: "The job's parameters are not known to this page." })));
  const out = el("section", { class: "report-results" }, el("h2", { text: "Results" }));
  rep.append(out);
  // drawn after the report is on screen, so the plots take its width
  renderInto(out, job, res, request);
  window.scrollTo(0, 0);
}
export function closeReport() {
  document.body.classList.remove("report-mode");
  $("report").hidden = true;
  $("report").replaceChildren();
}
