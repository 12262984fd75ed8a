// static/js/history.js: the job history: filters by kind and status, paging, cache hits
// marked, links to each result.
import { $, el } from "./dom.js";
import { api, errorText } from "./api.js";
import { showView, onView } from "./views.js";
import { trackJob, cacheHits } from "./run.js";
let histNext = null;
export async function loadHistory(before) {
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
