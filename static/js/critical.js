// static/js/critical.js: critical_speeds (issue 16, docs/API-results.md section 1): the WOB x
// rpm chart (rows of WOB, the rpm bands to avoid shaded, each critical speed marked with its
// whirl direction and order, the operating point of the rpm/WOB inputs marked and judged),
// the table of critical speeds, the safe windows at every WOB and the Campbell diagram of a
// chosen WOB.
import { el, fmt, niceStep } from "./dom.js";
import { dispUnit, toDisp, parseQuantity } from "./units.js";
import { linePlot, plotBox, pngButton, kvTable, COLORS, forceU, fDisp, note, markFigure } from "./plots.js";

const ORDER_COLORS = ["#1f5f99", "#8e44ad", "#d68910", "#17a2b8", "#6d4c41", "#2e8b57"];

// The verdict for an operating point (rpm, WOB in N): the avoid bands of the computed WOBs
// next to it (both neighbours when it lies between two), the crossings inside them.
export function judge(res, rpm, wob) {
  const ws = res.wobs || [];
  if (!ws.length || !isFinite(rpm) || !isFinite(wob)) return { ok: null, text: "give an rpm and a WOB" };
  const sorted = [...ws].sort((a, b) => a.wob_n - b.wob_n);
  const below = sorted.filter((w) => w.wob_n <= wob), above = sorted.filter((w) => w.wob_n >= wob);
  const lo = below.length ? below[below.length - 1] : sorted[0], hi = above.length ? above[0] : sorted[sorted.length - 1];
  const near = lo === hi ? [lo] : [lo, hi];
  const outside = wob < sorted[0].wob_n || wob > sorted[sorted.length - 1].wob_n;
  for (const w of near) {
    if (w.buckled) return { ok: false, text: "buckled at " + fmt(fDisp(w.wob_n), 4) + " " + forceU() };
    for (const b of w.avoid_bands || []) if (rpm >= b.from_rpm && rpm <= b.to_rpm) {
      const cs = (b.critical_speeds || []).map((i) => w.critical_speeds[i]).filter(Boolean);
      return { ok: false, text: "inside the band " + fmt(b.from_rpm, 4) + "–" + fmt(b.to_rpm, 4) + " rpm at " + fmt(fDisp(w.wob_n), 4) + " " + forceU() +
        (cs.length ? " (" + cs.map((c) => "mode " + c.mode + " " + c.whirl + " " + c.order + "× at " + fmt(c.rpm, 4) + " rpm").join("; ") + ")" : "") };
    }
  }
  return { ok: true, text: "outside every band to avoid" + (near.length > 1 ? " at the computed WOBs on either side" : "") + (outside ? " (the WOB is outside the computed range)" : "") };
}

function chart(area, res, op) {
  const { fig, cap } = plotBox(area, "Critical speeds: WOB x rpm, bands to avoid (±" + fmt(100 * (res.margin ?? 0.1), 3) + " %) shaded");
  const W = 760, H = 380, L = 78, R = 16, T = 14, B = 46;
  const c = el("canvas", { width: W, height: H, role: "img", "aria-label": "critical speed map over rpm and WOB" });
  fig.append(c);
  const g = c.getContext("2d");
  const ws = [...(res.wobs || [])].sort((a, b) => a.wob_n - b.wob_n);
  const r0 = res.rpm_from ?? 0, r1 = res.rpm_to ?? Math.max(1, ...ws.flatMap((w) => (w.critical_speeds || []).map((k) => k.rpm)));
  const wv = ws.map((w) => fDisp(w.wob_n));
  const wstep = wv.length > 1 ? Math.min(...wv.slice(1).map((v, i) => v - wv[i])) : Math.max(1, Math.abs(wv[0] || 1));
  const y0 = (wv[0] ?? 0) - wstep / 2, y1 = (wv[wv.length - 1] ?? 1) + wstep / 2;
  const X = (r) => L + (r - r0) / ((r1 - r0) || 1) * (W - L - R), Y = (v) => T + (1 - (v - y0) / ((y1 - y0) || 1)) * (H - T - B);
  g.fillStyle = "#fff"; g.fillRect(0, 0, W, H);
  let marks = 0;
  ws.forEach((w, i) => {
    const lo = i ? (wv[i - 1] + wv[i]) / 2 : y0, hi = i + 1 < wv.length ? (wv[i] + wv[i + 1]) / 2 : y1;
    const yt = Y(hi), yb = Y(lo);
    g.fillStyle = w.buckled ? "#bbb" : "#cfe8d5";
    g.fillRect(X(r0), yt, X(r1) - X(r0), yb - yt - 1);
    if (w.buckled) { g.fillStyle = "#333"; g.font = "11px system-ui, sans-serif"; g.fillText("buckled", X(r0) + 6, (yt + yb) / 2 + 4); return; }
    g.fillStyle = "rgba(192,57,43,0.45)";
    for (const b of w.avoid_bands || []) g.fillRect(X(Math.max(r0, b.from_rpm)), yt, X(Math.min(r1, b.to_rpm)) - X(Math.max(r0, b.from_rpm)), yb - yt - 1);
  });
  // the critical speeds, joined across WOBs per (mode, whirl, order): ▲ forward, ▼ backward
  const lines = new Map();
  ws.forEach((w, i) => { for (const k of w.critical_speeds || []) {
    const key = k.mode + "|" + k.whirl + "|" + k.order;
    if (!lines.has(key)) lines.set(key, []);
    lines.get(key).push([k.rpm, wv[i]]);
  } });
  const orders = [...new Set([...lines.keys()].map((k) => Number(k.split("|")[2])))].sort((a, b) => a - b);
  for (const [key, pts] of lines) {
    const [, whirl, order] = key.split("|");
    const col = ORDER_COLORS[orders.indexOf(Number(order)) % ORDER_COLORS.length];
    g.strokeStyle = col; g.fillStyle = col; g.lineWidth = 1.3; g.setLineDash(whirl === "backward" ? [4, 3] : []);
    g.beginPath(); pts.forEach(([r, v], j) => (j ? g.lineTo(X(r), Y(v)) : g.moveTo(X(r), Y(v)))); g.stroke(); g.setLineDash([]);
    for (const [r, v] of pts) {
      const x = X(r), y = Y(v), d = whirl === "backward" ? 1 : -1;
      g.beginPath(); g.moveTo(x, y + 5 * d); g.lineTo(x - 5, y - 4 * d); g.lineTo(x + 5, y - 4 * d); g.closePath(); g.fill();
      marks++;
    }
  }
  // axes
  g.strokeStyle = "#333"; g.lineWidth = 1; g.strokeRect(L, T, W - L - R, H - T - B);
  g.fillStyle = "#333"; g.font = "11px system-ui, sans-serif"; g.textAlign = "center";
  const st = niceStep((r1 - r0) / 8);
  for (let r = Math.ceil(r0 / st) * st; r <= r1 + 1e-9; r += st) { g.fillRect(X(r), H - B, 1, 4); g.fillText(fmt(r, 4), X(r), H - B + 15); }
  g.textAlign = "right";
  wv.forEach((v) => g.fillText(fmt(v, 4), L - 5, Y(v) + 4));
  const xl = "rotation speed (rpm)", yl = "WOB (" + forceU() + ")";
  g.textAlign = "center"; g.fillText(xl, L + (W - L - R) / 2, H - 8);
  g.save(); g.translate(14, T + (H - T - B) / 2); g.rotate(-Math.PI / 2); g.fillText(yl, 0, 0); g.restore();
  // the operating point
  if (op && isFinite(op.rpm) && isFinite(op.wob)) {
    const x = X(op.rpm), y = Y(fDisp(op.wob));
    g.strokeStyle = "#000"; g.lineWidth = 2.5;
    g.beginPath(); g.moveTo(x - 8, y - 8); g.lineTo(x + 8, y + 8); g.moveTo(x + 8, y - 8); g.lineTo(x - 8, y + 8); g.stroke();
    g.beginPath(); g.arc(x, y, 10, 0, 2 * Math.PI); g.stroke();
  }
  const legend = el("p", { class: "muted legend" }, "Green: safe; red: within the margin of a critical speed; grey: buckled. ▲ solid: forward whirl, ▼ dashed: backward whirl; colour by order: ",
    ...orders.map((o, i) => el("span", { class: "ord ord-" + (i % ORDER_COLORS.length), text: o + "× " })), "; ⊗ the operating point.");
  fig.append(legend);
  markFigure(fig, xl, yl, marks + ws.length, lines.size);
  fig.dataset.operating = op ? "1" : "0";
  pngButton(cap, () => c, "critical speed map");
}

export function renderCriticalSpeeds(res, area) {
  const ws = Array.isArray(res.wobs) ? res.wobs : null;
  if (!ws) { note(area, "This result has no wobs[] (not a critical_speeds result of the issue 16 contract)."); kvTable(area, Object.entries(res).filter(([, v]) => typeof v !== "object")); return; }
  kvTable(area, [["rpm range", fmt(res.rpm_from, 4) + "–" + fmt(res.rpm_to, 4) + " rpm"], ["orders", (res.orders || []).join(", ")],
    ["margin", fmt(100 * (res.margin ?? 0.1), 3) + " %"], ["axial load model", res.axial_load || ""],
    ["first critical speed", typeof res.first_critical_rpm === "number" ? fmt(res.first_critical_rpm, 4) + " rpm" : "none in the range"],
    ["safe at every WOB", (res.safe_at_all_wobs || []).map((w) => fmt(w.from_rpm, 4) + "–" + fmt(w.to_rpm, 4) + " rpm").join(", ") || "no rpm window"]]);
  // the operating point: rpm and WOB in the shown unit
  const w0 = ws.length ? ws[Math.floor(ws.length / 2)].wob_n : 0;
  const rpmIn = el("input", { type: "text", size: 7, id: "op-rpm", "aria-label": "operating rpm", value: fmt(((res.rpm_from ?? 0) + (res.rpm_to ?? 100)) / 2, 4) });
  const wobIn = el("input", { type: "text", size: 7, id: "op-wob", "aria-label": "operating WOB in " + forceU(), value: fmt(fDisp(w0), 4) });
  const verdict = el("p", { id: "op-verdict", role: "status" });
  const ctl = el("div", { class: "toolbar" }, el("label", {}, "operating point: ", rpmIn, " rpm"), el("label", {}, " WOB ", wobIn, " " + forceU()), verdict);
  area.append(ctl);
  const holder = el("div");
  area.append(holder);
  const draw = () => {
    holder.replaceChildren();
    const rpm = Number(rpmIn.value), w = parseQuantity(wobIn.value, "force");
    const op = { rpm, wob: w.error ? NaN : w.si };
    chart(holder, res, op);
    const j = judge(res, op.rpm, op.wob);
    verdict.textContent = (j.ok === true ? "✔ safe: " : j.ok === false ? "✘ avoid: " : "") + j.text;
    verdict.className = j.ok === false ? "error" : j.ok ? "status-succeeded" : "muted";
    verdict.dataset.ok = String(j.ok);
  };
  rpmIn.addEventListener("change", draw);
  wobIn.addEventListener("change", draw);
  draw();
  // the critical speeds, one row each
  const t = el("table", { class: "grid", id: "critical-table" }, el("caption", { text: "Critical speeds (order × rpm / 60 = whirl frequency)" }),
    el("thead", {}, el("tr", {}, ...["WOB (" + forceU() + ")", "mode", "whirl", "order", "critical rpm", "frequency (Hz)", "band to avoid (rpm)"].map((h) => el("th", { text: h })))));
  const tb = el("tbody");
  for (const w of ws) {
    if (w.buckled) { tb.append(el("tr", { class: "bad" }, el("td", { text: fmt(fDisp(w.wob_n), 4) }), el("td", { colspan: 6, text: "buckled: every rpm avoided" }))); continue; }
    for (const k of w.critical_speeds || []) tb.append(el("tr", {}, el("td", { text: fmt(fDisp(w.wob_n), 4) }), el("td", { text: k.mode }), el("td", { text: k.whirl }),
      el("td", { text: k.order + "×" }), el("td", { text: fmt(k.rpm, 5) }), el("td", { text: fmt(k.frequency_hz, 4) }),
      el("td", { text: Array.isArray(k.band_rpm) ? fmt(k.band_rpm[0], 4) + "–" + fmt(k.band_rpm[1], 4) : "" })));
  }
  t.append(tb);
  area.append(t);
  // the Campbell diagram of one WOB
  const withCurves = ws.filter((w) => Array.isArray(w.curves) && w.curves.length && Array.isArray(w.curves[0].rpm));
  if (!withCurves.length) return;
  const sel = el("select", { "aria-label": "WOB of the Campbell diagram" }, ...withCurves.map((w, i) => el("option", { value: String(i), text: fmt(fDisp(w.wob_n), 4) + " " + forceU() })));
  const cb = el("div");
  area.append(el("label", { class: "field" }, el("span", { class: "lbl", text: "Campbell diagram at WOB" }), sel), cb);
  const drawCampbell = () => {
    cb.replaceChildren();
    const w = withCurves[Number(sel.value)];
    const x = w.curves[0].rpm;
    const series = w.curves.map((c, i) => ({ label: "mode " + c.mode + " " + (c.whirl || ""), data: c.frequency_hz, dash: c.whirl === "backward" ? [3, 2] : undefined, color: COLORS[i % COLORS.length] }));
    let fmax = 0;
    for (const c of w.curves) for (const v of c.frequency_hz) if (isFinite(v)) fmax = Math.max(fmax, v);
    const exc = (res.orders || [1]).map((k) => ({ label: k + "× rpm", data: x.map((r) => k * r / 60), dash: [6, 4], color: "#888" }));
    linePlot(cb, "Campbell diagram at " + fmt(fDisp(w.wob_n), 4) + " " + forceU(), x, [...series, ...exc],
      { xlabel: "rotation speed (rpm)", ylabel: "whirl frequency (Hz)", bands: (w.avoid_bands || []).map((b) => [b.from_rpm, b.to_rpm]), yrange: [0, 1.15 * fmax || 1] });
  };
  sel.addEventListener("change", drawCampbell);
  drawCampbell();
}
