// static/js/results.js: a finished job's result, drawn by the renderer of its kind. A renderer
// is fn(result, container, helpers): helpers = {job, request (the request the job ran with, or
// null), el, fmt, dispUnit, toDisp, linePlot, orbitPlot, kvTable, scalarsOf, nestedTables}; a
// kind without a row is drawn as tables. The result's warnings come first, above the renderer's box.
import { $, el, fmt } from "./dom.js";
import { api, errorText } from "./api.js";
import { dispUnit, toDisp } from "./units.js";
import { linePlot, orbitPlot, kvTable, scalarsOf, nestedTables, renderGeneric } from "./plots.js";
import { renderModes } from "./modal.js";
import { renderCampbell } from "./campbell.js";
import { renderBuckling } from "./buckling.js";
import { renderFreqResp, renderTimeResp } from "./response.js";
import { renderShock } from "./shock.js";
import { renderIdSurface } from "./surface.js";
import { renderWhirlLumped, renderWhirlFem, renderKinematics } from "./whirl.js";
import { renderIdWhirl } from "./whirlid.js";
import { renderStickSlip } from "./stickslip.js";
import { renderCriticalSpeeds } from "./critical.js";
import { openReport } from "./report.js";

// The renderer registry: one line per kind. A new kind's module exports its renderer, is
// imported above (import { renderStickSlip } from "./stickslip.js";) and gets its line here
// ("torsional.stick_slip": renderStickSlip,).
const RENDERERS = {
  "modal.axial": renderModes,
  "modal.torsional": renderModes,
  "modal.lateral": renderModes,
  "campbell.lateral": renderCampbell,
  buckling: renderBuckling,
  "response.frequency": renderFreqResp,
  "response.time": renderTimeResp,
  shock_absorber: renderShock,
  "identify.surface": renderIdSurface,
  "whirl.lumped": renderWhirlLumped,
  "whirl.fem": renderWhirlFem,
  "whirl.kinematics": renderKinematics,
  "identify.whirl": renderIdWhirl,
  "torsional.stick_slip": renderStickSlip,
  critical_speeds: renderCriticalSpeeds,
};

// The request each job ran with: the one this page sent, else the server's canonical request
// (GET /api/v1/jobs/{id}/request, issue 16) when it has one. Renderers read the geometry the
// result may lack from it (a whirl orbit's clearance).
const sentRequests = new Map();
let noRequestEndpoint = false;  // a server without /request answers 404 once, then is not asked
export function rememberRequest(id, body) { sentRequests.set(id, body); }
async function requestOf(job) {
  if (sentRequests.has(job.id)) return sentRequests.get(job.id);
  if (!job.links || !job.links.self || (noRequestEndpoint && !job.links.request)) return null;
  const r = await api(job.links.request || job.links.self + "/request");
  if (r.status === 404 && !(r.body && r.body.error && r.body.error.code !== "not_found")) noRequestEndpoint = true;
  const q = r.status === 200 && r.body && typeof r.body === "object" ? r.body : null;
  if (q) sentRequests.set(job.id, q);
  return q;
}

// The result's warnings (DESIGN: `warnings[]` of {code, message}, at the top or in
// `simulation`), shown above everything else: a result that is not physical says so first.
export function showWarnings(res, area) {
  const ws = [...(Array.isArray(res.warnings) ? res.warnings : []), ...(res.simulation && Array.isArray(res.simulation.warnings) ? res.simulation.warnings : [])];
  if (!ws.length) return;
  const box = el("div", { class: "warnings", role: "alert" }, el("strong", { text: ws.length === 1 ? "Warning" : ws.length + " warnings" }));
  const ul = el("ul");
  for (const w of ws) ul.append(el("li", { "data-code": (w && w.code) || "" }, el("code", { text: (w && w.code) || "warning" }), " ", (w && w.message) || String(w)));
  box.append(ul);
  area.append(box);
}

// Draws `res` of `kind` into `area` (the registry's renderer, else tables); the result
// area of the page and the report both use it. job: {id, kind, links} (may be a stub).
export function renderInto(area, job, res, request) {
  showWarnings(res, area);
  const helpers = { job, request, el, fmt, dispUnit, toDisp, linePlot, orbitPlot, kvTable, scalarsOf, nestedTables };
  // a renderer owns its own box (some empty their container first)
  const body = el("div", { class: "result-body" });
  area.append(body);
  try { (RENDERERS[job.kind] || renderGeneric)(res, body, helpers); } catch (e) {
    body.append(el("p", { class: "error", text: "cannot draw this result: " + e.message }));
  }
}
// The page's result area emptied: a result is only ever shown under the form of its own kind.
export function clearResult() {
  const area = $("result-area");
  area.replaceChildren();
  delete area.dataset.kind;
  delete area.dataset.job;
  delete area.dataset.pending;
}

export async function showResult(job) {
  const area = $("result-area");
  area.replaceChildren(el("p", { class: "muted", text: "loading the result…" }));
  area.dataset.pending = job.id;
  const [r, request] = await Promise.all([api(job.links.result), requestOf(job)]);
  // the kind changed (or another job was started) while the result loaded: not this one's place
  if ($("kind").value !== job.kind || (area.dataset.pending && area.dataset.pending !== job.id)) return;
  area.replaceChildren();
  delete area.dataset.pending;
  if (r.status !== 200) { area.append(el("p", { class: "error", text: errorText(r) })); return; }
  const res = r.body;
  area.dataset.kind = job.kind;
  area.dataset.job = job.id;
  const links = el("p", { class: "downloads" }, el("strong", { text: "Download: " }),
    el("a", { href: job.links.result, download: job.id + ".json", text: "result JSON" }), " · ",
    el("a", { href: job.links.result + "?format=csv", download: job.id + ".csv", text: "CSV" }), " · ",
    el("button", { type: "button", class: "small secondary", id: "report-open", text: "Printable report", onclick: () => openReport(job, res, request) }));
  area.append(links);
  renderInto(area, job, res, request);
  const raw = el("details", {}, el("summary", { text: "raw result" }), el("pre", { text: JSON.stringify(res, null, 1).slice(0, 200000) }));
  area.append(raw);
}
