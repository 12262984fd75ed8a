// static/js/stickslip.js: the dashboard's renderer of torsional.stick_slip results (time plots
// of bit and surface rpm and of the torques, the summary, the stability modes) and the severity
// map of a batch sweep over rpm x WOB. An ES module, registered in results.js.
//
// helpers (all optional): { el(tag, attrs, ...kids), linePlot(area, title, x, series, opt),
// fmt(v, digits) } as app.js has them; without them the module draws with uPlot directly.

import { conv, toDisp, dispUnit, factorOf } from "./units.js";
import { markFigure } from "./plots.js";

const COLORS = ["#1f6feb", "#c0392b", "#2e8b57", "#8e44ad", "#d35400"];

function fallbackEl(tag, attrs, ...kids) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (k === "text") e.textContent = v;
    else if (k === "class") e.className = v;
    else e.setAttribute(k, v);
  }
  for (const c of kids) e.append(c);
  return e;
}

function fallbackFmt(v, d) {
  if (typeof v !== "number" || !isFinite(v)) return "—";
  const a = Math.abs(v);
  return a !== 0 && (a >= 1e6 || a < 1e-3) ? v.toExponential(d - 1) : String(Number(v.toPrecision(d)));
}

// A time plot with uPlot (the way app.js's linePlot draws: x not a time scale, one y axis).
function fallbackLinePlot(area, title, x, series, opt, el) {
  const fig = el("figure", { class: "plot" }, el("figcaption", { text: title }));
  const holder = el("div", { class: "uplot-holder" });
  fig.append(holder);
  area.append(fig);
  if (typeof uPlot === "undefined") {
    holder.append(el("p", { class: "error", text: "charting library not loaded" }));
    return null;
  }
  const clean = (a) => a.map((v) => (typeof v === "number" && isFinite(v) ? v : null));
  const ax = { stroke: "#333", grid: { stroke: "#e4e7ea" } };
  // eslint-disable-next-line no-undef
  return new uPlot({
    width: Math.min(760, Math.max(320, area.clientWidth - 20)), height: 300,
    scales: { x: { time: false } },
    axes: [{ ...ax, label: opt.xlabel }, { ...ax, label: opt.ylabel, size: 70 }],
    series: [{ label: opt.xlabel }, ...series.map((s, i) => ({ label: s.label, stroke: s.color || COLORS[i], width: 1.5 }))],
    legend: { show: true, live: false },
  }, [clean(x), ...series.map((s) => clean(s.data))], holder);
}

export function renderStickSlip(result, container, helpers) {
  const h = helpers || {};
  const el = h.el || fallbackEl, fmt = h.fmt || fallbackFmt;
  const plot = (area, title, x, series, opt) =>
    (h.linePlot ? h.linePlot(area, title, x, series, opt) : fallbackLinePlot(area, title, x, series, opt, el));
  container.replaceChildren();
  if (!result || !Array.isArray(result.time_s)) {
    container.append(el("p", { class: "error", text: "this result has no time series" }));
    return;
  }
  // summary: the regime first, then the numbers DESIGN 5.5 names; torques in N*m or lbf*ft
  const tq = conv("torque"), T = (v) => fmt(typeof v === "number" ? v * tq.f : v, 4);
  const rows = [
    ["regime", result.regime],
    ["stick-slip severity", fmt(result.stick_slip_severity, 3)],
    ["period (s)", result.period_s > 0 ? fmt(result.period_s, 4) : "—"],
    ["bit rpm max", fmt(result.bit_rpm_max, 4)],
    ["stuck fraction", fmt(result.stuck_fraction, 3)],
    ["surface torque (" + tq.unit + ")", T(result.surface_torque_min_n_m) + " to " + T(result.surface_torque_max_n_m)],
    ["static friction torque (" + tq.unit + ")", T(result.static_friction_torque_n_m)],
    ["twist at breakover (rad)", fmt(result.twist_at_breakover_rad, 4)],
    ["rotating friction torque (" + tq.unit + ")", T(result.rotating_friction_torque_n_m)],
  ];
  const st = result.stability;
  if (st) rows.push(["critical rpm", st.critical_rpm === null ? "above the search range" : fmt(st.critical_rpm, 4)]);
  const table = el("table", { class: "summary" });
  for (const [k, v] of rows) table.append(el("tr", {}, el("th", { text: k }), el("td", { text: String(v) })));
  container.append(table);
  if (result.regime === "stick_slip")
    container.append(el("p", { class: "warning", text: "The bit sticks: stick-slip. Raise the rpm above the critical speed, lower the WOB, or use a soft-torque drive." }));

  const t = result.time_s;
  plot(container, "Speed", t, [
    { label: "bit rpm", data: result.bit_rpm, color: COLORS[1] },
    { label: "surface rpm", data: result.surface_rpm, color: COLORS[0] },
  ], { xlabel: "time (s)", ylabel: "rotation speed (rpm)" });
  const sc = (a) => (Array.isArray(a) ? a.map((v) => (typeof v === "number" ? v * tq.f : v)) : []);
  plot(container, "Torque", t, [
    { label: "surface torque (" + tq.unit + ")", data: sc(result.surface_torque_n_m), color: COLORS[0] },
    { label: "bit torque (" + tq.unit + ")", data: sc(result.bit_torque_n_m), color: COLORS[1] },
  ], { xlabel: "time (s)", ylabel: "torque (" + tq.unit + ")" });

  if (st && Array.isArray(st.modes) && st.modes.length) {
    const mt = el("table", { class: "modes" },
      el("tr", {}, el("th", { text: "mode" }), el("th", { text: "frequency (Hz)" }), el("th", { text: "growth rate (1/s)" })));
    for (const m of st.modes)
      mt.append(el("tr", { class: m.growth_rate_per_s > 0 ? "unstable" : "stable" },
        el("td", { text: String(m.mode) }), el("td", { text: fmt(m.frequency_hz, 5) }),
        el("td", { text: fmt(m.growth_rate_per_s, 4) })));
    container.append(el("h4", { text: "Linearised stability at " + fmt(st.linearised_at_rpm, 4) + " rpm" }), mt);
  }
}

// The column of a batch summary row whose name ends with one of the suffixes.
function column(rows, suffixes) {
  const keys = Object.keys(rows[0] || {});
  return keys.find((k) => suffixes.some((s) => k === s || k.endsWith("." + s))) || null;
}

// Severity map of a sweep over rpm x WOB: batchSummaryRows are the rows of a batch's CSV
// summary as objects (column -> value), with a swept rpm column (params.top_drive.rpm), a
// swept WOB column (params.bit.wob) and the stick_slip_severity headline. Cells coloured from
// green (0, smooth) to red (>= 1, the bit stops), the regime's initial in each cell.
export function renderSeverityMap(batchSummaryRows, container) {
  const el = fallbackEl;
  container.replaceChildren();
  const rows = (batchSummaryRows || []).filter((r) => r && r.stick_slip_severity !== "" && r.stick_slip_severity != null);
  const rk = column(rows, ["rpm", "top_drive.rpm"]), wk = column(rows, ["wob", "bit.wob"]);
  if (!rows.length || !rk || !wk) {
    container.append(el("p", { class: "error", text: "the batch has no rpm x WOB sweep with stick_slip_severity" }));
    return;
  }
  // sweep cells are as the user wrote them: a number is SI (Hz, N), a string carries its unit
  // the factors of GET /api/v1/units (frequency: rpm, Hz; force: N, kN, lbf, klbf ...)
  const num = (v) => {
    if (typeof v === "number") return v;
    const m = /^\s*([-+0-9.eE]+)\s*([A-Za-z/]*)\s*$/.exec(String(v));
    if (!m) return NaN;
    if (!m[2]) return parseFloat(m[1]);
    const f = factorOf("frequency", m[2]) ?? factorOf("force", m[2]);
    return f === undefined ? NaN : parseFloat(m[1]) * f;
  };
  const xs = [...new Set(rows.map((r) => num(r[rk])))].filter(isFinite).sort((a, b) => a - b);
  const ys = [...new Set(rows.map((r) => num(r[wk])))].filter(isFinite).sort((a, b) => a - b);
  const cw = Math.max(34, Math.min(60, Math.floor(600 / xs.length))), ch = Math.max(20, Math.min(40, Math.floor(360 / ys.length)));
  const left = 100, bottom = 62, top = 10, keyW = 120;
  const cv = el("canvas", { width: String(left + cw * xs.length + 20 + keyW), height: String(top + ch * ys.length + bottom), role: "img",
    "aria-label": "stick-slip severity over rotation speed and WOB" });
  const g = cv.getContext("2d");
  g.fillStyle = "#fff"; g.fillRect(0, 0, cv.width, cv.height);
  g.font = "11px system-ui, sans-serif";
  const colour = (s) => {
    const u = Math.max(0, Math.min(1, s));
    return "rgb(" + Math.round(46 + 146 * u) + "," + Math.round(139 - 82 * u) + "," + Math.round(87 - 44 * u) + ")";
  };
  let cells = 0;
  for (const r of rows) {
    const i = xs.indexOf(num(r[rk])), j = ys.indexOf(num(r[wk]));
    if (i < 0 || j < 0) continue;
    const x = left + i * cw, y = top + (ys.length - 1 - j) * ch, s = num(r.stick_slip_severity);
    g.fillStyle = isFinite(s) ? colour(s) : "#ccc";
    g.fillRect(x, y, cw - 1, ch - 1);
    if (isFinite(s)) cells++;
    g.fillStyle = "#fff";
    const tag = r.regime === "stick_slip" ? "S" : r.regime === "torsional_oscillation" ? "O" : r.regime === "smooth" ? "·" : "";
    g.fillText(tag + (isFinite(s) ? " " + s.toFixed(2) : ""), x + 3, y + ch / 2 + 4);
  }
  g.fillStyle = "#1d232a";
  const fu = dispUnit("force");
  xs.forEach((v, i) => g.fillText(String(Math.round(v * 60)), left + i * cw + 2, top + ch * ys.length + 14));
  ys.forEach((v, j) => g.fillText(Number(toDisp(v, "force").toPrecision(3)) + " " + fu, 26, top + (ys.length - 1 - j) * ch + ch / 2 + 4));
  const xl = "rotation speed (rpm)", yl = "WOB (" + fu + ")";
  g.fillText(xl, left + (cw * xs.length) / 2 - 40, top + ch * ys.length + 34);
  g.save(); g.translate(12, top + (ch * ys.length) / 2 + 20); g.rotate(-Math.PI / 2); g.fillText(yl, 0, 0); g.restore();
  // colour key: severity 0 (smooth) to 1 (the bit stops)
  const kx = left + cw * xs.length + 20;
  for (let k = 0; k <= 20; k++) { g.fillStyle = colour(1 - k / 20); g.fillRect(kx, top + k * 8, 16, 8); }
  g.fillStyle = "#1d232a";
  g.fillText("severity 1", kx + 20, top + 10); g.fillText("severity 0", kx + 20, top + 168);
  const fig = el("figure", { class: "plot severity-map" }, el("figcaption", { text: "Stick-slip severity over rpm x WOB (S: stick-slip, O: oscillation, ·: smooth)" }), cv);
  markFigure(fig, xl, yl, cells, 1);
  container.append(fig);
}
