// static/js/history.js: the job history: filters by kind and status, paging, cache hits
// marked, the model's name and the headline result of each job, links to each result.
import { $, el } from "./dom.js";
import { api, errorText } from "./api.js";
import { showView, onView } from "./views.js";
import { trackJob, cacheHits, jobModels } from "./run.js";
import { buildParamsForm } from "./params.js";
import { clearResult } from "./results.js";
import { headlineOf } from "./headline.js";
let histNext = null;
let headlineQueue = [], headlineBusy = 0;

// Headlines: from the job when the server sends one (`headline`), else from its result,
// fetched two at a time (a page is 25 jobs).
function queueHeadline(j, td) {
  if (j.headline && typeof j.headline === "object") {
    td.textContent = Object.entries(j.headline).map(([k, v]) => k + " " + v).join(", ");
    return;
  }
  headlineQueue.push([j, td]);
  pumpHeadlines();
}
async function pumpHeadlines() {
  while (headlineBusy < 2 && headlineQueue.length) {
    const [j, td] = headlineQueue.shift();
    headlineBusy++;
    api(j.links.result).then((r) => {
      td.textContent = r.status === 200 ? headlineOf(j.kind, r.body) || "—" : "";
      td.dataset.done = "1";
    }).finally(() => { headlineBusy--; pumpHeadlines(); });
  }
}
export async function loadHistory(before) {
  const q = new URLSearchParams({ limit: "25" });
  if ($("hist-kind").value) q.set("kind", $("hist-kind").value);
  if ($("hist-status").value) q.set("status", $("hist-status").value);
  if (before) q.set("before", before);
  const r = await api("/api/v1/jobs?" + q);
  const tb = $("history").tBodies[0];
  if (!before) { tb.replaceChildren(); headlineQueue = []; }
  if (r.status !== 200) { tb.append(el("tr", {}, el("td", { colspan: 9, class: "error", text: errorText(r) }))); return; }
  const names = jobModels();
  for (const j of r.body.jobs || []) {
    const res = el("td"), head = el("td", { class: "headline" });
    if (j.status === "succeeded") {
      res.append(el("button", { type: "button", class: "small", text: "show", onclick: () => {
        showView("analysis");
        if ($("kind").value !== j.kind) { $("kind").value = j.kind; buildParamsForm(j.kind); }
        clearResult();
        trackJob(j);
      } }), " ",
        el("a", { href: j.links.result, download: j.id + ".json", text: "JSON" }), " ",
        el("a", { href: j.links.result + "?format=csv", download: j.id + ".csv", text: "CSV" }));
      queueHeadline(j, head);
    }
    const mname = j.model_name || (j.model && j.model.name) || names[j.id] || "";
    tb.append(el("tr", { "data-job": j.id }, el("td", { text: (j.created_at || "").replace("T", " ").replace(/\.\d+Z$/, "Z") }), el("td", { class: "mono", text: j.id }),
      el("td", { text: j.kind }), el("td", { text: j.label || "" }), el("td", { class: "model-name", text: mname }),
      el("td", { class: "status-" + j.status }, j.status, hitBadge(j), j.error ? el("span", { class: "muted", text: " " + j.error.message }) : null),
      el("td", {}, el("progress", { max: 1, value: j.progress || 0, "aria-label": "progress of " + j.id })), head, res));
  }
  histNext = r.body.next || null;
  $("hist-more").hidden = !histNext;
}

export function hitBadge(j) {
  const n = typeof j.cache_hits === "number" ? j.cache_hits : cacheHits()[j.id] || (j.cached ? 1 : 0);
  return n ? el("span", { class: "badge", title: "identical requests answered from this stored result", text: "cache hit" + (n > 1 ? " ×" + n : "") }) : null;
}

// The history's controls; it reloads whenever its view is shown.
export function initHistory() {
  $("hist-refresh").addEventListener("click", () => loadHistory());
  $("hist-kind").addEventListener("change", () => loadHistory());
  $("hist-status").addEventListener("change", () => loadHistory());
  $("hist-more").addEventListener("click", () => loadHistory(histNext));
  onView("history", () => loadHistory());
}
