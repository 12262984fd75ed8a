// static/app.js: the small drilldyn page: lists kinds (GET /api/v1/kinds), submits a
// request (POST /api/v1/jobs), lists jobs newest first with paging and shows a result.
// No framework; every value from the server is inserted as text, never as HTML.
"use strict";

const api = (path, opts) => fetch(path, opts).then(async (r) => {
  const text = await r.text();
  let body = null;
  try { body = text ? JSON.parse(text) : null; } catch (e) { body = text; }
  return { status: r.status, body };
});

const $ = (id) => document.getElementById(id);

function el(tag, text, cls) {
  const e = document.createElement(tag);
  if (text !== undefined && text !== null) e.textContent = String(text);
  if (cls) e.className = cls;
  return e;
}

function errorText(r) {
  const e = r.body && r.body.error;
  if (!e) return "HTTP " + r.status;
  return e.code + (e.path ? " at " + e.path : "") + ": " + e.message;
}

async function loadHealth() {
  const r = await api("/api/v1/health");
  const h = $("health");
  if (r.status === 200) {
    const q = r.body.queue || {};
    h.textContent = r.body.status + " · " + r.body.version + " · " + (q.queued || 0) +
      " queued, " + (q.running || 0) + " running";
  } else {
    h.textContent = "server: " + errorText(r);
  }
}

async function loadKinds() {
  const r = await api("/api/v1/kinds");
  const ul = $("kinds");
  ul.replaceChildren();
  if (r.status !== 200) { ul.append(el("li", errorText(r), "error")); return; }
  for (const k of r.body.kinds) {
    const li = el("li");
    li.append(el("strong", k.kind), el("span", k.summary, "summary"));
    li.addEventListener("click", () => {
      for (const x of ul.children) x.classList.remove("selected");
      li.classList.add("selected");
      $("request").value = JSON.stringify(k.example, null, 2);
    });
    ul.append(li);
  }
  if (ul.firstChild && !$("request").value) ul.firstChild.click();
}

async function submit() {
  const out = $("submit-status");
  let body;
  try { body = JSON.stringify(JSON.parse($("request").value)); } catch (e) {
    out.textContent = "not valid JSON: " + e.message; out.className = "error"; return;
  }
  out.textContent = "submitting…"; out.className = "muted";
  const r = await api("/api/v1/jobs?wait=10", {
    method: "POST", headers: { "Content-Type": "application/json" }, body,
  });
  if (r.status === 200 || r.status === 201) {
    out.textContent = (r.body.cached ? "already computed: " : "job ") + r.body.id + " " + r.body.status;
    out.className = "status-" + r.body.status;
    await loadJobs();
    if (r.body.status === "succeeded") showResult(r.body);
  } else {
    out.textContent = errorText(r); out.className = "error";
  }
}

let nextBefore = null;

async function loadJobs(before) {
  const r = await api("/api/v1/jobs?limit=20" + (before ? "&before=" + encodeURIComponent(before) : ""));
  const tbody = $("jobs").tBodies[0];
  if (!before) tbody.replaceChildren();
  if (r.status !== 200) { tbody.append(el("tr", errorText(r), "error")); return; }
  for (const j of r.body.jobs) {
    const tr = el("tr");
    const btn = el("button", "result", "small");
    btn.disabled = j.status !== "succeeded";
    btn.addEventListener("click", () => showResult(j));
    const action = el("td");
    action.append(btn);
    tr.append(el("td", j.id, "mono"), el("td", j.kind), el("td", j.status + (j.error ? " (" + j.error.message + ")" : ""), "status-" + j.status),
      el("td", Math.round(100 * j.progress) + "%"), el("td", j.created_at), action);
    tbody.append(tr);
  }
  nextBefore = r.body.next;
  $("more").hidden = !nextBefore;
}

async function showResult(job) {
  $("result-id").textContent = job.id;
  const r = await api(job.links.result);
  $("result").textContent = r.status === 200 ? JSON.stringify(r.body, null, 2) : errorText(r);
}

document.addEventListener("DOMContentLoaded", () => {
  $("submit").addEventListener("click", submit);
  $("refresh").addEventListener("click", () => { loadJobs(); loadHealth(); });
  $("more").addEventListener("click", () => loadJobs(nextBefore));
  loadHealth();
  loadKinds();
  loadJobs();
});
