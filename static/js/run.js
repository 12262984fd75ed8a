// static/js/run.js: running a job: the request from the forms, submit, progress, cancel,
// the 422 shown next to its field, cache hits remembered for the history.
import { $, clearAllErrors, showFieldError, inputForPath } from "./dom.js";
import { api, errorText } from "./api.js";
import { kindByName, paramsState } from "./params.js";
import { modelForRequest, prune } from "./model.js";
import { showView } from "./views.js";
import { showResult, rememberRequest } from "./results.js";
import { modelName } from "./model.js";
export let currentJob = null;
let pollTimer = 0;
export function buildRequest() {
  const kind = $("kind").value;
  const k = kindByName(kind);
  const body = { kind, params: prune(paramsState) };
  if (k && k.example && k.example.model) body.model = modelForRequest();
  const label = $("job-label").value.trim();
  if (label) body.label = label;
  return body;
}
export async function runJob() {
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
  const body = buildRequest();
  const r = await api("/api/v1/jobs", { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) });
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
  noteJobModel(r.body.id, body.model ? modelName() : "(no model)");
  rememberRequest(r.body.id, body);
  trackJob(r.body);
}
// The server marks a cache hit only on the POST that found it; this browser remembers them
// for the history (a server-side count, if the job carries "cache_hits", is shown instead).
export function cacheHits() { try { return JSON.parse(localStorage.getItem("drilldyn.cacheHits") || "{}"); } catch (e) { return {}; } }
export function noteCacheHit(id) {
  const h = cacheHits();
  h[id] = (h[id] || 0) + 1;
  const keys = Object.keys(h);
  if (keys.length > 500) delete h[keys[0]];
  localStorage.setItem("drilldyn.cacheHits", JSON.stringify(h));
}
// The model's name of each job submitted from this browser (the API's model has no name;
// the history shows it), kept like the cache hits.
export function jobModels() { try { return JSON.parse(localStorage.getItem("drilldyn.jobModels") || "{}"); } catch (e) { return {}; } }
export function noteJobModel(id, name) {
  if (!name) return;
  const h = jobModels();
  h[id] = name;
  const keys = Object.keys(h);
  if (keys.length > 2000) delete h[keys[0]];
  try { localStorage.setItem("drilldyn.jobModels", JSON.stringify(h)); } catch (e) { /* private mode */ }
}
export function trackJob(job) {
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
// The kind changed: the job on screen is forgotten (its polling stops, its status goes).
export function forgetJob() {
  currentJob = null;
  clearTimeout(pollTimer);
  $("progress").hidden = true;
  $("cancel").hidden = true;
  const st = $("run-status");
  st.textContent = ""; st.className = ""; delete st.dataset.status;
}
export async function cancelJob() {
  if (!currentJob) return;
  const r = await api(currentJob.links.self, { method: "DELETE" });
  if (r.status >= 400) { $("run-status").textContent = "cancel: " + errorText(r); return; }
  const j = await api(currentJob.links.self);
  if (j.status === 200) trackJob(j.body);
}

