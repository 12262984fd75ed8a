// static/js/batches.js: batches in the dashboard (DESIGN 5.3, 5.6): a sweep over the request
// of the Analysis view submitted as a batch, the batches listed (the server's list, GET /api/v1/batches) with their
// progress, one batch's cases and its summary table (GET /api/v1/batches/{id}?format=csv,
// headline columns in the chosen units), the CSV download, and the stick-slip severity map
// of an rpm x WOB sweep of torsional.stick_slip.
import { $, el, fmt } from "./dom.js";
import { api, errorText } from "./api.js";
import { onView, showView } from "./views.js";
import { buildRequest, noteJobModel } from "./run.js";
import { kvConvert } from "./plots.js";
import { dispUnit, toDisp, factorOf, isUnit, dimsOfUnit } from "./units.js";
import { renderSeverityMap } from "./stickslip.js";
import { modelName } from "./model.js";

const STORE = "drilldyn.batches";
let pollTimer = 0, shownId = null;
// The batches this browser submitted or opened, newest first: what it remembers of them
// (kind, model), and the list itself on a server without GET /api/v1/batches.
export function knownBatches() { try { return JSON.parse(localStorage.getItem(STORE) || "[]"); } catch (e) { return []; } }
function remember(b, extra) {
  const list = knownBatches().filter((x) => x.id !== b.id);
  const old = knownBatches().find((x) => x.id === b.id) || {};
  list.unshift(Object.assign({}, old, { id: b.id, label: b.label || old.label || "", created_at: b.created_at || old.created_at || "", total: b.total }, extra || {}));
  try { localStorage.setItem(STORE, JSON.stringify(list.slice(0, 200))); } catch (e) { /* private mode */ }
}

// RFC 4180 CSV (the summary quotes cells with commas or quotes) to rows of objects.
export function parseCsv(text) {
  const rows = [];
  let row = [], cell = "", q = false;
  for (let i = 0; i < text.length; i++) {
    const ch = text[i];
    if (q) {
      if (ch === '"' && text[i + 1] === '"') { cell += '"'; i++; } else if (ch === '"') q = false; else cell += ch;
    } else if (ch === '"') q = true;
    else if (ch === ",") { row.push(cell); cell = ""; }
    else if (ch === "\n" || ch === "\r") { if (ch === "\r" && text[i + 1] === "\n") i++; row.push(cell); rows.push(row); row = []; cell = ""; }
    else cell += ch;
  }
  if (cell !== "" || row.length) { row.push(cell); rows.push(row); }
  const head = rows.shift() || [];
  return { head, rows: rows.filter((r) => r.length > 1 || r[0] !== "").map((r) => Object.fromEntries(head.map((h, i) => [h, r[i] ?? ""]))) };
}

// The server's batch list (GET /api/v1/batches: this key's batches, newest first), with what
// this browser remembers of each (kind, model); this browser's own list on an older server.
async function batchList() {
  const local = knownBatches();
  const r = await api("/api/v1/batches?limit=100");
  if (r.status !== 200 || !r.body || !Array.isArray(r.body.batches)) return local;
  const byId = Object.fromEntries(local.map((x) => [x.id, x]));
  return r.body.batches.map((b) => Object.assign({}, byId[b.id] || {}, { id: b.id, label: b.label || (byId[b.id] || {}).label || "", created_at: b.created_at, total: b.total }));
}

async function refreshList() {
  const tb = $("batch-list").tBodies[0];
  const list = await batchList();
  tb.replaceChildren();
  if (!list.length) tb.append(el("tr", {}, el("td", { colspan: 6, class: "muted", text: "No batch yet: submit a sweep above, or open one by its id." })));
  for (const b of list) {
    const st = el("td", { class: "muted", text: "…" }), pr = el("progress", { max: 1, value: 0, "aria-label": "progress of batch " + b.id });
    tb.append(el("tr", { "data-batch": b.id }, el("td", { text: (b.created_at || "").replace("T", " ").replace(/\.\d+Z$/, "Z") }),
      el("td", { class: "mono", text: b.id }), el("td", { text: [b.label, b.kind, b.model].filter(Boolean).join(" · ") }), st, el("td", {}, pr),
      el("td", {}, el("button", { type: "button", class: "small", text: "open", onclick: () => openBatch(b.id) }))));
    api("/api/v1/batches/" + encodeURIComponent(b.id)).then((r) => {
      if (r.status !== 200) { st.textContent = errorText(r); st.className = "error"; return; }
      st.textContent = r.body.status + " (" + (r.body.counts.succeeded || 0) + "/" + r.body.total + ")";
      st.className = "status-" + r.body.status;
      pr.value = r.body.progress || 0;
    });
  }
}

function casesTable(b) {
  const cols = b.columns || [];
  const t = el("table", { class: "grid", id: "batch-cases" }, el("caption", { text: "Cases" }),
    el("thead", {}, el("tr", {}, el("th", { text: "#" }), ...cols.map((c) => el("th", { text: c })), el("th", { text: "kind" }), el("th", { text: "status" }), el("th", { text: "result" }))));
  const tb = el("tbody");
  for (const j of b.jobs || []) tb.append(el("tr", {}, el("td", { text: j.index }), ...cols.map((c) => el("td", { text: j.inputs && j.inputs[c] !== undefined ? String(j.inputs[c]) : "" })),
    el("td", { text: j.kind }), el("td", { class: "status-" + j.status, text: j.status + (j.cached ? " (cached)" : "") + (j.error ? " — " + j.error.message : "") }),
    el("td", {}, j.status === "succeeded" ? el("a", { href: j.self + "/result", download: j.id + ".json", text: "JSON" }) : "")));
  t.append(tb);
  return t;
}
// A sweep cell as the user typed it ("20 kN"), with its value in the chosen unit when that
// differs ("20 kN = 4.496 klbf"); rpm, numbers and words as typed.
const SHOWN_Q = { force: "force", mass: "mass", stiffness: "stiffness", pressure: "modulus", density: "density", torque: "torque" };
function inputShown(v) {
  const m = /^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(\S+)\s*$/.exec(String(v));
  if (!m || !isUnit(m[2])) return v;
  const dim = dimsOfUnit(m[2])[0];
  const q = dim === "length" ? (["mm", "cm", "in"].includes(m[2]) ? "diameter" : "length") : SHOWN_Q[dim];
  if (!q || dispUnit(q) === m[2]) return v;
  const si = Number(m[1]) * factorOf(dim, m[2]);
  return v + " = " + fmt(toDisp(si, q), 4) + " " + dispUnit(q);
}
// The summary table: the headline columns named in the chosen units (first_critical_load_n
// -> first_critical_load (klbf)), numbers converted.
function summaryTable(sum, cols) {
  const skip = new Set(["job_id", "cached"]);
  const head = sum.head.filter((h) => !skip.has(h));
  const conv = (h, v) => {
    if (cols.includes(h)) return [h, inputShown(v)];
    if (v === "" || isNaN(Number(v))) return [h, v];
    const [name, x] = kvConvert(h, Number(v));
    return [name, typeof x === "number" ? fmt(x, 5) : String(x)];
  };
  const t = el("table", { class: "grid", id: "batch-summary" }, el("caption", { text: "Summary (headline results per case)" }));
  const sample = sum.rows.find((r) => head.every((h) => r[h] !== "")) || sum.rows[0] || {};
  t.append(el("thead", {}, el("tr", {}, ...head.map((h) => el("th", { text: cols.includes(h) ? h : conv(h, sample[h] !== undefined && sample[h] !== "" ? sample[h] : "0")[0] })))));
  const tb = el("tbody");
  for (const r of sum.rows) tb.append(el("tr", {}, ...head.map((h) => el("td", { text: conv(h, r[h])[1] }))));
  t.append(tb);
  return t;
}

export async function openBatch(id) {
  clearTimeout(pollTimer);
  shownId = id;
  const box = $("batch-detail");
  const r = await api("/api/v1/batches/" + encodeURIComponent(id));
  if (shownId !== id) return;
  if (r.status !== 200) { box.replaceChildren(el("p", { class: "error", text: "batch " + id + ": " + errorText(r) })); return; }
  const b = r.body;
  remember(b);
  const final = ["succeeded", "failed", "cancelled"].includes(b.status);
  const parts = [el("h3", { text: "Batch " + b.id + (b.label ? " — " + b.label : "") }),
    el("p", { id: "batch-status", "data-status": b.status, class: "status-" + b.status },
      b.status + ": " + (b.counts.succeeded || 0) + " succeeded, " + (b.counts.running || 0) + " running, " + (b.counts.queued || 0) + " queued, " +
      (b.counts.failed || 0) + " failed, " + (b.counts.cancelled || 0) + " cancelled of " + b.total + (b.cached ? " (" + b.cached + " cached)" : "") + " ",
      el("progress", { id: "batch-progress", max: 1, value: b.progress || 0, "aria-label": "batch progress" })),
    el("p", { class: "downloads" }, el("strong", { text: "Download: " }), el("a", { id: "batch-csv", href: b.links.csv, download: b.id + "-summary.csv", text: "summary CSV" }), " · ",
      el("a", { href: b.links.self, download: b.id + ".json", text: "batch JSON" }),
      final ? "" : el("button", { type: "button", class: "small danger", text: "Cancel queued cases", onclick: async () => { await api(b.links.self, { method: "DELETE" }); openBatch(id); } }))];
  // the summary first, then the page replaced at once (no half-drawn batch on screen)
  const sumBox = el("div", { id: "batch-summary-box" }), mapBox = el("div", { id: "batch-map" });
  const c = await api(b.links.csv);
  if (shownId !== id) return;
  box.replaceChildren(...parts, sumBox, mapBox, casesTable(b));
  if (c.status === 200 && typeof c.body === "string") {
    const sum = parseCsv(c.body);
    sumBox.append(summaryTable(sum, b.columns || []));
    // the severity map: stick-slip cases over an rpm x WOB sweep
    if (sum.head.includes("stick_slip_severity") && sum.rows.some((x) => x.stick_slip_severity !== "")) {
      const withInputs = sum.rows.map((x) => Object.assign({}, x, { stick_slip_severity: x.stick_slip_severity === "" ? "" : Number(x.stick_slip_severity) }));
      renderSeverityMap(withInputs, mapBox);
    }
  } else sumBox.append(el("p", { class: "error", text: "summary: " + errorText(c) }));
  box.dataset.status = b.status;
  if (!final) pollTimer = setTimeout(() => { if (shownId === id && !$("view-batches").hidden) openBatch(id); }, 1000);
  else refreshList();
}

async function submitBatch() {
  const st = $("batch-submit-status");
  const base = buildRequest();
  const label = $("batch-label").value.trim();
  const body = { base, sweep_csv: $("batch-sweep").value.trim() + "\n" };
  if (label) body.label = label;
  st.className = ""; st.textContent = "submitting…";
  const r = await api("/api/v1/batches", { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) });
  if (r.status !== 200 && r.status !== 201) { st.className = "error"; st.textContent = "Rejected: " + errorText(r); st.dataset.status = "rejected"; return; }
  st.textContent = "batch " + r.body.id + " of " + r.body.total + " cases submitted";
  st.dataset.status = "submitted";
  remember(r.body, { kind: base.kind, model: modelName() });
  for (const j of r.body.jobs || []) noteJobModel(j.id, base.model ? modelName() : "(no model)");
  await refreshList();
  openBatch(r.body.id);
}

export function initBatches() {
  $("batch-submit").addEventListener("click", submitBatch);
  $("batch-open").addEventListener("click", () => { const id = $("batch-id").value.trim(); if (id) openBatch(id); });
  $("batch-kind-note").textContent = "";
  onView("batches", () => {
    $("batch-kind-note").textContent = "Base request: " + $("kind").value + " with the parameters of the Analysis view" + (modelName() ? " on " + modelName() : "") + ".";
    refreshList();
    if (shownId) openBatch(shownId);
  });
  $("batch-use-analysis").addEventListener("click", () => showView("analysis"));
}
