// static/js/plots.js: uPlot line plots (log axes, depth downwards, shaded bands), x-y orbits
// with equal axes on a plain canvas, PNG downloads with title and legend, and the tables of
// result scalars shown in the chosen unit system.
import { el, fmt } from "./dom.js";
import { dispUnit, toDisp } from "./units.js";
export const COLORS = ["#1f5f99", "#c0392b", "#2e8b57", "#8e44ad", "#d68910", "#17a2b8", "#6d4c41", "#e91e63", "#546e7a", "#7cb342"];
export function plotBox(area, title) {
  const fig = el("figure", { class: "plot" });
  const cap = el("figcaption", {}, el("span", { text: title }));
  fig.append(cap);
  area.append(fig);
  return { fig, cap };
}
// The PNG: white background, the title above, the legend (label, colour) below the plot.
export function pngButton(cap, canvasGetter, name, legend) {
  cap.append(el("button", { type: "button", class: "small secondary png", text: "PNG", "aria-label": "download " + name + " as PNG",
    onclick: () => {
      const src = canvasGetter();
      const items = legend ? legend() : [];
      const perRow = Math.max(1, Math.floor(src.width / 190));
      const out = el("canvas", { width: src.width, height: src.height + 28 + 18 * Math.ceil(items.length / perRow) });
      const g = out.getContext("2d");
      g.fillStyle = "#fff"; g.fillRect(0, 0, out.width, out.height);
      g.fillStyle = "#1d232a"; g.font = "bold 14px system-ui, sans-serif"; g.fillText(name, 8, 18);
      g.drawImage(src, 0, 26);
      g.font = "12px system-ui, sans-serif";
      items.forEach(([label, color], i) => {
        const x = 10 + (i % perRow) * 190, y = src.height + 40 + 18 * Math.floor(i / perRow);
        g.fillStyle = color; g.fillRect(x, y - 9, 14, 4);
        g.fillStyle = "#1d232a"; g.fillText(label, x + 20, y - 3);
      });
      const a = el("a", { href: out.toDataURL("image/png"), download: name.replace(/[^\w.-]+/g, "_") + ".png" });
      document.body.append(a); a.click(); a.remove();
    } }));
}
// x: array, series: [{label, data}], opt: {xlabel, ylabel, logx, logy, width, height, bands}
export function linePlot(area, title, x, series, opt) {
  opt = opt || {};
  const { fig, cap } = plotBox(area, title);
  const holder = el("div", { class: "uplot-holder" });
  fig.append(holder);
  if (typeof uPlot === "undefined") { holder.append(el("p", { class: "error", text: "charting library not loaded" })); return null; }
  const clean = (a, log) => a.map((v) => (typeof v !== "number" || !isFinite(v) || (log && v <= 0) ? null : v));
  const data = [clean(x, opt.logx), ...series.map((s) => clean(s.data, opt.logy))];
  // opt.depth: x is depth along the string, drawn downwards (x vertical, top at 0)
  const tick = (log) => (uu, splits) => splits.map((v) => (v === null ? "" : log && v > 0 && Math.abs(Math.log10(v)) >= 3 ? v.toExponential(0).replace("+", "") : fmt(v, 4)));
  const ax = { stroke: "#333", grid: { stroke: "#e4e7ea" } };
  const u = new uPlot({
    width: opt.width || (opt.depth ? 540 : Math.min(760, Math.max(320, area.clientWidth - 20))), height: opt.height || (opt.depth ? 520 : 300),
    scales: { x: { time: false, distr: opt.logx ? 3 : 1, ori: opt.depth ? 1 : 0, dir: opt.depth ? -1 : 1,
      range: opt.logx ? (uu, mn, mx) => [mn, mx] : undefined },
      y: { distr: opt.logy ? 3 : 1, range: opt.yrange, ori: opt.depth ? 0 : 1 } },
    axes: [{ ...ax, values: tick(opt.logx), label: opt.xlabel, side: opt.depth ? 3 : 2, size: opt.depth ? 70 : 50 },
      { ...ax, values: tick(opt.logy), label: opt.ylabel, side: opt.depth ? 0 : 3, size: opt.depth ? 50 : 70 }],
    series: [{ label: opt.xlabel || "x" }, ...series.map((s, i) => ({ label: s.label, stroke: s.color || COLORS[i % COLORS.length],
      width: 1.5, dash: s.dash, points: { show: !!s.points }, spanGaps: false }))],
    legend: { show: series.length > 0, live: false },
    hooks: opt.bands ? { drawClear: [(uu) => drawBands(uu, opt.bands)] } : {},
  }, data, holder);
  fig.dataset.series = String(series.length);
  pngButton(cap, () => u.ctx.canvas, title, () => u.series.slice(1).map((x) => [x.label, typeof x.stroke === "function" ? x.stroke(u, 1) : x.stroke]));
  return u;
}
export function drawBands(u, bands) {
  const ctx = u.ctx;
  ctx.save();
  ctx.fillStyle = "rgba(192,57,43,0.13)";
  for (const [a, b] of bands) {
    const x0 = u.valToPos(a, "x", true), x1 = u.valToPos(b, "x", true);
    ctx.fillRect(Math.min(x0, x1), u.bbox.top, Math.abs(x1 - x0), u.bbox.height);
  }
  ctx.restore();
}
// x-y orbits on a plain canvas with equal axes (uPlot wants sorted x).
export function orbitPlot(area, title, paths, unitScale, unitName) {
  const { fig, cap } = plotBox(area, title);
  const W = 360, H = 360, pad = 44;
  const c = el("canvas", { width: W, height: H, role: "img", "aria-label": title });
  fig.append(c);
  const ctx = c.getContext("2d");
  let m = 0;
  for (const p of paths) for (let i = 0; i < p.x.length; i++) m = Math.max(m, Math.abs(p.x[i]), Math.abs(p.y[i]));
  if (p0(paths) && p0(paths).circle) m = Math.max(m, p0(paths).circle);
  m = m * 1.08 || 1;
  const sx = (W - 2 * pad) / (2 * m);
  const X = (v) => W / 2 + v * sx, Y = (v) => H / 2 - v * sx;
  ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, W, H);
  ctx.strokeStyle = "#e4e7ea"; ctx.lineWidth = 1;
  ctx.strokeRect(pad, pad, W - 2 * pad, H - 2 * pad);
  ctx.beginPath(); ctx.moveTo(W / 2, pad); ctx.lineTo(W / 2, H - pad); ctx.moveTo(pad, H / 2); ctx.lineTo(W - pad, H / 2); ctx.stroke();
  ctx.fillStyle = "#333"; ctx.font = "11px system-ui, sans-serif"; ctx.textAlign = "center";
  ctx.fillText(fmt(-m * unitScale, 3), pad, H - pad + 14); ctx.fillText(fmt(m * unitScale, 3), W - pad, H - pad + 14);
  ctx.fillText("x (" + unitName + ")", W / 2, H - 8);
  ctx.save(); ctx.translate(12, H / 2); ctx.rotate(-Math.PI / 2); ctx.fillText("y (" + unitName + ")", 0, 0); ctx.restore();
  paths.forEach((p, k) => {
    if (p.circle) { ctx.strokeStyle = "#999"; ctx.setLineDash([4, 3]); ctx.beginPath(); ctx.arc(X(0), Y(0), p.circle * sx, 0, 2 * Math.PI); ctx.stroke(); ctx.setLineDash([]); }
    ctx.strokeStyle = p.color || COLORS[k % COLORS.length]; ctx.lineWidth = 1.2; ctx.beginPath();
    for (let i = 0; i < p.x.length; i++) (i ? ctx.lineTo : ctx.moveTo).call(ctx, X(p.x[i]), Y(p.y[i]));
    ctx.stroke();
  });
  let ly = pad - 26;
  paths.forEach((p, k) => { if (!p.label) return; ctx.fillStyle = p.color || COLORS[k % COLORS.length]; ctx.textAlign = "left"; ctx.fillText(p.label, pad + (k % 2) * 150, ly + 12 * Math.floor(k / 2)); });
  pngButton(cap, () => c, title);
  return c;
}
export const p0 = (a) => a[0];

// Result scalars named with their SI unit (DESIGN 5.1: whirl_radius_m, wob_n, mass_kg) are
// shown in the chosen unit system.
export function kvConvert(k, v) {
  const m = typeof v === "number" ? /^(.+)_(m|n|kg)$/.exec(k) : null;
  if (!m) return [k, v];
  const q = m[2] === "n" ? "force" : m[2] === "kg" ? "mass" : Math.abs(v) < 1 ? "diameter" : "length";
  return [m[1] + " (" + dispUnit(q) + ")", toDisp(v, q)];
}
export function kvTable(area, rows, caption) {
  const t = el("table", { class: "kv" });
  if (caption) t.append(el("caption", { text: caption }));
  for (const [k, v] of rows.map(([a, b]) => kvConvert(a, b))) t.append(el("tr", {}, el("th", { scope: "row", text: k }), el("td", { text: typeof v === "number" ? fmt(v, 6) : typeof v === "object" ? JSON.stringify(v) : String(v) })));
  area.append(t);
  return t;
}
export function scalarsOf(obj) { return Object.entries(obj || {}).filter(([, v]) => v === null || typeof v !== "object"); }
export const forceU = () => dispUnit("force"), lenU = () => dispUnit("length");
export const fDisp = (n) => toDisp(n, "force");
export function normShape(v) { const m = Math.max(...v.map(Math.abs)) || 1; return v.map((a) => a / m); }
export function nestedTables(area, obj, prefix) {
  for (const [k, v] of Object.entries(obj || {})) {
    if (!v || typeof v !== "object" || Array.isArray(v)) continue;
    const name = (prefix ? prefix + "." : "") + k;
    if (scalarsOf(v).length) kvTable(area, scalarsOf(v), name);
    if (!prefix) nestedTables(area, v, name);
  }
}
// A result without its own renderer: its scalars and the scalars of its objects.
export function renderGeneric(res, area) {
  kvTable(area, scalarsOf(res));
  nestedTables(area, res);
}
