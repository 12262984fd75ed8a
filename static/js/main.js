// static/js/main.js: the dashboard's start (imported by static/app.js): the unit table of the
// server first (GET /api/v1/units), then the drillstring, the kinds and their params form,
// the views, the unit switch and the header (health, API key).
import { $, el } from "./dom.js";
import { api, apiKey, errorText, KEY_STORE } from "./api.js";
import { loadUnits, setUnitSystem, unitSystem } from "./units.js";
import { model, setModel, emptyModel, normaliseModel, renderModel, modelForRequest } from "./model.js";
import { kinds, setKinds, kindByName, buildParamsForm, convertParamFields } from "./params.js";
import { buildRequest, runJob, cancelJob, currentJob, forgetJob } from "./run.js";
import { showResult, clearResult, renderInto } from "./results.js";
import { initBatches } from "./batches.js";
import { initLogs, unitsChanged } from "./logs.js";
import { initHistory } from "./history.js";
import { VIEWS, showView } from "./views.js";

function setUnits(sys) {
  // a field still being edited is committed in the unit it was typed in, before the switch
  const act = document.activeElement;
  if (act && act !== $("units") && act.matches("input, textarea")) act.blur();
  setUnitSystem(sys);
  $("units").value = unitSystem;
  localStorage.setItem("drilldyn.units", unitSystem);
  renderModel();
  convertParamFields();
  unitsChanged();
  if (currentJob && currentJob.status === "succeeded") showResult(currentJob);
}
function loadModelObject(m, from) {
  setModel(normaliseModel(m));
  renderModel();
  $("model-status").textContent = "loaded " + from;
  $("model-name").value = from;
}
async function loadKinds() {
  const r = await api("/api/v1/kinds");
  if (r.status !== 200) { $("kind-summary").textContent = "kinds: " + errorText(r); return; }
  setKinds(r.body.kinds || []);
  const ks = $("kind"), ps = $("preset"), hk = $("hist-kind");
  for (const k of kinds) {
    ks.append(el("option", { value: k.kind, text: k.kind }));
    hk.append(el("option", { value: k.kind, text: k.kind }));
    if (k.example && k.example.model) ps.append(el("option", { value: k.kind, text: "example of " + k.kind }));
  }
  buildParamsForm(ks.value);
  if (!model.sections.length && kinds[0] && kinds[0].example && kinds[0].example.model) loadModelObject(kinds[0].example.model, "example of " + kinds[0].kind);
}
async function loadHealth(staticBanner) {
  const r = await api("/api/v1/health");
  const h = $("health");
  if (r.status === 200) {
    const q = r.body.queue || {};
    h.textContent = r.body.status + " · " + r.body.version + " · " + (q.queued || 0) + " queued, " + (q.running || 0) + " running";
  } else h.textContent = "server: " + errorText(r);
  if (r.status === 200 && r.body.static === "incomplete") staticBanner("the server's dashboard files are incomplete");
}
function bindControls() {
  for (const v of VIEWS) $("tab-" + v).addEventListener("click", () => showView(v));
  // arrow keys move between the tabs (WAI-ARIA tabs pattern)
  document.querySelector("nav[role=tablist]").addEventListener("keydown", (e) => {
    if (e.key !== "ArrowRight" && e.key !== "ArrowLeft") return;
    const i = VIEWS.findIndex((v) => $("tab-" + v).getAttribute("aria-selected") === "true");
    const n = VIEWS[(i + (e.key === "ArrowRight" ? 1 : VIEWS.length - 1)) % VIEWS.length];
    showView(n);
    $("tab-" + n).focus();
  });
  $("units").addEventListener("change", () => setUnits($("units").value));
  $("preset-load").addEventListener("click", () => { const k = kindByName($("preset").value); if (k) loadModelObject(k.example.model, "example of " + k.kind); });
  $("model-new").addEventListener("click", () => { setModel(emptyModel()); renderModel(); $("model-status").textContent = "empty model"; $("model-name").value = ""; });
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
  $("kind").addEventListener("change", () => { forgetJob(); clearResult(); buildParamsForm($("kind").value); });
  $("kind-example-model").addEventListener("click", () => { const k = kindByName($("kind").value); if (k && k.example.model) loadModelObject(k.example.model, "example of " + k.kind); });
  $("run").addEventListener("click", runJob);
  $("cancel").addEventListener("click", cancelJob);
  initLogs();
  initHistory();
  initBatches();
  // the API key field of the header
  const key = $("apikey");
  key.value = apiKey();
  key.addEventListener("change", () => {
    try { localStorage.setItem(KEY_STORE, key.value.trim()); } catch (e) { /* private mode */ }
  });
}

// staticBanner(why): app.js's banner for a dashboard that cannot draw.
export async function start(staticBanner) {
  bindControls();
  window.buildRequest = buildRequest;  // the request the page would send (browser tests, console)
  // a result object drawn by its kind's renderer into a fresh area (browser tests of fields a
  // server may not send yet, console): returns the area
  window.drilldynRender = (kind, res, request) => {
    const area = el("div", { class: "render-test", "data-kind": kind });
    forgetJob();
    $("result-area").dataset.pending = "drilldynRender";  // a result still loading does not replace this one
    $("result-area").replaceChildren(el("p", { class: "note", text: "A " + kind + " result object drawn by its renderer (drilldynRender), not a job of this server." }), area);
    renderInto(area, { id: "local", kind, links: {} }, res, request || null);
    return area.querySelectorAll("figure.plot").length;
  };
  setUnitSystem(localStorage.getItem("drilldyn.units"));
  $("units").value = unitSystem;
  loadHealth(staticBanner);
  const bad = await loadUnits(api);
  if (bad) { $("model-status").textContent = "cannot convert units: " + bad; return; }
  renderModel();
  loadKinds();
}
