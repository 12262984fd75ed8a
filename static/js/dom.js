// static/js/dom.js: small DOM and formatting helpers of the dashboard, and the field errors
// (a 422's message next to the offending input). Every value from the server is inserted as
// text, never as HTML.
export const $ = (id) => document.getElementById(id);
export function el(tag, attrs, ...kids) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === undefined || v === null || v === false) continue;
    if (k === "text") e.textContent = String(v);
    else if (k === "class") e.className = v;
    else if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v === true ? "" : String(v));
  }
  for (const c of kids) if (c !== null && c !== undefined) e.append(c);
  return e;
}
export const clone = (v) => JSON.parse(JSON.stringify(v));
export function fmt(v, digits) {
  if (typeof v !== "number" || !isFinite(v)) return v === null || v === undefined ? "" : String(v);
  if (v === 0) return "0";
  const a = Math.abs(v);
  if (a >= 1e-3 && a < 1e7) return String(Number(v.toPrecision(digits || 6)));
  return v.toExponential((digits || 6) - 1).replace(/\.?0+e/, "e");
}

export function niceStep(raw) {
  const p = Math.pow(10, Math.floor(Math.log10(raw || 1)));
  const n = raw / p;
  return (n < 1.5 ? 1 : n < 3.5 ? 2 : n < 7.5 ? 5 : 10) * p;
}

/* ---------- field errors (422 next to the offending field) ---------- */
export function clearFieldError(inp) {
  inp.removeAttribute("aria-invalid");
  const m = inp.parentElement && inp.parentElement.querySelector(".field-error");
  if (m) m.remove();
}
export function showFieldError(inp, message) {
  clearFieldError(inp);
  for (let d = inp.closest("details"); d; d = d.parentElement.closest("details")) d.open = true;
  inp.setAttribute("aria-invalid", "true");
  const msg = el("span", { class: "field-error", role: "alert", text: message, id: "err-" + Math.random().toString(36).slice(2) });
  inp.setAttribute("aria-describedby", msg.id);
  inp.after(msg);
}
export function clearAllErrors() { for (const i of document.querySelectorAll("[aria-invalid]")) clearFieldError(i); }
// The input whose data-path is `path`, or of its nearest parent path.
export function inputForPath(path) {
  let p = path;
  while (p) {
    const e = document.querySelector('[data-path="' + CSS.escape(p) + '"]');
    if (e) return e;
    const cut = Math.max(p.lastIndexOf("."), p.lastIndexOf("["));
    p = cut > 0 ? p.slice(0, cut) : "";
  }
  return null;
}

