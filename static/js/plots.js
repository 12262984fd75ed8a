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
  // a log axis shows at most LOG_DECADES below the largest value: a spectrum of exact data
  // reaches 1e-39 (35 decades), past what a plot can show and what uPlot's log ticks take
  const LOG_DECADES = 15;
  const top = (arrs) => arrs.reduce((m, a) => a.reduce((mm, v) => (typeof v === "number" && isFinite(v) && v > mm ? v : mm), m), 0);
  const floorX = opt.logx ? top([x]) * 10 ** -LOG_DECADES : 0, floorY = opt.logy ? top(series.map((s) => s.data)) * 10 ** -LOG_DECADES : 0;
  const clean = (a, log, floor) => a.map((v) => (typeof v !== "number" || !isFinite(v) || (log && (v <= 0 || v < floor)) ? null : v));
  const data = [clean(x, opt.logx, floorX), ...series.map((s) => clean(s.data, opt.logy, floorY))];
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
  const xs = data[0].filter((v) => v !== null);
  if (xs.length) { fig.dataset.xmin = String(xs.reduce((a, b) => Math.min(a, b))); fig.dataset.xmax = String(xs.reduce((a, b) => Math.max(a, b))); }
  fig.dataset.xlabel = opt.xlabel || "";
  fig.dataset.ylabel = opt.ylabel || "";
  fig.dataset.points = String(data[0].filter((v, i) => v !== null && data.slice(1).some((d) => d[i] !== null && d[i] !== undefined)).length);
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
// x-y orbits on a plain canvas with equal axes (uPlot wants sorted x). paths: [{x, y, label,
// color}] in SI; opt.circles: [{r, cx, cy, label, color, dash}] in SI (hole, clearance, bit
// outline), drawn to the same scale and counted in the extent; opt.xlabel/ylabel name the axes.
export function orbitPlot(area, title, paths, unitScale, unitName, opt) {
  opt = opt || {};
  const { fig, cap } = plotBox(area, title);
  const W = 380, H = 380, pad = 48;
  const c = el("canvas", { width: W, height: H, role: "img", "aria-label": title });
  fig.append(c);
  const ctx = c.getContext("2d");
  const circles = (opt.circles || []).filter((k) => typeof k.r === "number" && isFinite(k.r) && k.r > 0);
  for (const p of paths) if (p.circle) circles.push({ r: p.circle, label: "clearance", color: "#999", dash: [4, 3] });
  let m = 0, n = 0;
  for (const p of paths) for (let i = 0; i < p.x.length; i++) if (isFinite(p.x[i]) && isFinite(p.y[i])) { m = Math.max(m, Math.abs(p.x[i]), Math.abs(p.y[i])); n++; }
  for (const k of circles) m = Math.max(m, Math.abs(k.cx || 0) + k.r, Math.abs(k.cy || 0) + k.r);
  m = m * 1.08 || 1;
  const sx = (W - 2 * pad) / (2 * m);
  const X = (v) => W / 2 + v * sx, Y = (v) => H / 2 - v * sx;
  ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, W, H);
  ctx.strokeStyle = "#e4e7ea"; ctx.lineWidth = 1;
  ctx.strokeRect(pad, pad, W - 2 * pad, H - 2 * pad);
  ctx.beginPath(); ctx.moveTo(W / 2, pad); ctx.lineTo(W / 2, H - pad); ctx.moveTo(pad, H / 2); ctx.lineTo(W - pad, H / 2); ctx.stroke();
  ctx.fillStyle = "#333"; ctx.font = "11px system-ui, sans-serif"; ctx.textAlign = "center";
  ctx.fillText(fmt(-m * unitScale, 3), pad, H - pad + 14); ctx.fillText(fmt(m * unitScale, 3), W - pad, H - pad + 14);
  ctx.fillText("0", W / 2, H - pad + 14);
  const xl = opt.xlabel || "x (" + unitName + ")", yl = opt.ylabel || "y (" + unitName + ")";
  ctx.fillText(xl, W / 2, H - 8);
  ctx.save(); ctx.translate(12, H / 2); ctx.rotate(-Math.PI / 2); ctx.fillText(yl, 0, 0); ctx.restore();
  for (const k of circles) {
    ctx.strokeStyle = k.color || "#777"; ctx.lineWidth = 1.3; ctx.setLineDash(k.dash || []);
    ctx.beginPath(); ctx.arc(X(k.cx || 0), Y(k.cy || 0), k.r * sx, 0, 2 * Math.PI); ctx.stroke(); ctx.setLineDash([]);
  }
  paths.forEach((p, k) => {
    ctx.strokeStyle = p.color || COLORS[k % COLORS.length]; ctx.lineWidth = 1.2; ctx.beginPath();
    let up = false;
    for (let i = 0; i < p.x.length; i++) {
      if (!isFinite(p.x[i]) || !isFinite(p.y[i]) || p.x[i] === null || p.y[i] === null) { up = false; continue; }
      (up ? ctx.lineTo : ctx.moveTo).call(ctx, X(p.x[i]), Y(p.y[i])); up = true;
    }
    ctx.stroke();
  });
  // legend: the paths, then the circles (dashed swatch)
  const items = [...paths.filter((p) => p.label).map((p) => [p.label, p.color || COLORS[paths.indexOf(p) % COLORS.length], null]),
    ...circles.filter((k) => k.label).map((k) => [k.label + " (r " + fmt(k.r * unitScale, 4) + " " + unitName + ")", k.color || "#777", k.dash || []])];
  ctx.textAlign = "left";
  const perRow = items.length <= 3 ? 1 : 2;
  items.forEach(([label, color, dash], i) => {
    const lx = 6 + (i % perRow) * (W / 2), ly = 12 + 13 * Math.floor(i / perRow);
    ctx.strokeStyle = color; ctx.lineWidth = 2; ctx.setLineDash(dash || []);
    ctx.beginPath(); ctx.moveTo(lx, ly - 4); ctx.lineTo(lx + 14, ly - 4); ctx.stroke(); ctx.setLineDash([]);
    ctx.fillStyle = "#1d232a"; ctx.fillText(label, lx + 18, ly);
  });
  fig.dataset.xlabel = xl; fig.dataset.ylabel = yl; fig.dataset.points = String(n); fig.dataset.series = String(paths.length);
  fig.dataset.circles = circles.map((k) => k.label || "").join(",");
  pngButton(cap, () => c, title);
  return c;
}
export const p0 = (a) => a[0];
// A figure drawn on a plain canvas (maps, charts): marks its axis titles and data count for
// the browser tests as linePlot does.
export function markFigure(fig, xlabel, ylabel, points, series) {
  fig.dataset.xlabel = xlabel; fig.dataset.ylabel = ylabel; fig.dataset.points = String(points); fig.dataset.series = String(series || 1);
}
// A note about a field the result lacks (an older server): said, never an error.
export function note(area, text) { area.append(el("p", { class: "note", text })); }

// Result scalars named with their SI unit (DESIGN 5.1: whirl_radius_m, wob_n, mass_kg) are
// shown in the chosen unit system.
const KV_SUFFIX = [["_n_s_m", "damping"], ["_n_m_rad", "rot_stiffness"], ["_kg_m2", "inertia"], ["_n_m", null], ["_m_s", "velocity"],
  ["_m", "len"], ["_n", "force"], ["_kg", "mass"]];
export function kvConvert(k, v) {
  if (typeof v !== "number") return [k, v];
  for (const [suf, q0] of KV_SUFFIX) {
    if (!k.endsWith(suf) || k.length === suf.length) continue;
    const base = k.slice(0, -suf.length);
    const q = q0 === "len" ? (Math.abs(v) < 1 ? "diameter" : "length") : q0 || (/stiffness/.test(base) ? "stiffness" : "torque");
    return [base + " (" + dispUnit(q) + ")", toDisp(v, q)];
  }
  const hz = /^(.+)_(hz|s|rpm|rad)$/.exec(k);
  return hz ? [hz[1] + " (" + { hz: "Hz", s: "s", rpm: "rpm", rad: "rad" }[hz[2]] + ")", v] : [k, v];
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
    // `units` names the SI units of the JSON fields (the raw result shows it); the tables are
    // in the chosen system
    if (!v || typeof v !== "object" || Array.isArray(v) || k === "units") continue;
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
