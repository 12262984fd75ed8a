// static/js/results.js: a finished job's result, drawn by the renderer of its kind. A renderer
// is fn(result, container, helpers): helpers = {job, el, fmt, dispUnit, toDisp, linePlot,
// orbitPlot, kvTable, scalarsOf, nestedTables}; a kind without a row is drawn as tables.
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
};

export async function showResult(job) {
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
  const helpers = { job, el, fmt, dispUnit, toDisp, linePlot, orbitPlot, kvTable, scalarsOf, nestedTables };
  try { (RENDERERS[job.kind] || renderGeneric)(res, area, helpers); } catch (e) {
    area.append(el("p", { class: "error", text: "cannot draw this result: " + e.message }));
  }
  const raw = el("details", {}, el("summary", { text: "raw result" }), el("pre", { text: JSON.stringify(res, null, 1).slice(0, 200000) }));
  area.append(raw);
}
