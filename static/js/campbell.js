// static/js/campbell.js: campbell.lateral: the Campbell diagram with the excitation
// orders, the critical speeds and the safe rpm windows within a margin; frequencies against WOB.
import { el, fmt, niceStep } from "./dom.js";
import { dispUnit, toDisp, factorOf, unitSystem } from "./units.js";
import { linePlot, orbitPlot, plotBox, pngButton, kvTable, scalarsOf, nestedTables, normShape, renderGeneric, COLORS, forceU, lenU, fDisp, note, markFigure } from "./plots.js";

// The critical speeds the server computed (campbell.lateral with orders and margin, issue 16):
// drawn as given, with the direction of each crossing.
function serverCritical(res, area, x, curves, series) {
  const crit = res.critical_speeds;
  const ords = Array.isArray(res.orders) ? res.orders : [...new Set(crit.map((c) => c.order))];
  const exc = ords.map((k) => ({ label: k + "× rpm", data: x.map((r) => k * r / 60), dash: [6, 4], color: "#888" }));
  let fmax = 0;
  for (const c of curves) for (const v of c.frequency_hz) if (isFinite(v)) fmax = Math.max(fmax, v);
  const bands = (res.avoid_bands || []).map((b) => [b.from_rpm, b.to_rpm]);
  linePlot(area, "Campbell diagram (critical speeds from the server)", x, [...series, ...exc], { xlabel: "rotation speed (rpm)", ylabel: "whirl frequency (Hz)", bands, yrange: [0, 1.15 * fmax || 1] });
  safeWindow(area, x[0], x[x.length - 1], bands, crit.map((c) => ({ rpm: c.rpm, mode: c.mode + " " + (c.whirl || ""), order: c.order })));
}

export function renderCampbell(res, area) {
  const curves = res.curves || [];
  if (!curves.length) { renderGeneric(res, area); return; }
  const byRpm = !!curves[0].rpm;
  const x = byRpm ? curves[0].rpm : curves[0].wob_n.map(fDisp);
  // the legend says the whirl direction of each curve (forward/backward; planar when unsplit)
  const dirOf = (c) => (c.whirl === "forward" || c.whirl === "backward" ? c.whirl : c.whirl === "planar" ? "planar (unsplit)" : "direction not given");
  const series = curves.map((c, i) => ({ label: "mode " + c.mode + " " + dirOf(c), data: c.frequency_hz,
    dash: c.whirl === "backward" ? [3, 2] : undefined, color: COLORS[Math.floor(i / 2) % COLORS.length] }));
  if (!curves.some((c) => c.whirl)) note(area, "This result does not say which curves whirl forward and which backward (a server before issue 16).");
  if (!byRpm) { linePlot(area, "Lateral frequencies against WOB", x, series, { xlabel: "WOB (" + forceU() + ")", ylabel: "frequency (Hz)" }); return; }
  if (Array.isArray(res.critical_speeds)) { serverCritical(res, area, x, curves, series); return; }
  const ctl = el("div", { class: "toolbar" });
  const orders = el("input", { type: "text", value: "1, 3", size: 8, "aria-label": "excitation orders" });
  const margin = el("input", { type: "text", value: "10", size: 4, "aria-label": "margin percent" });
  // excitation presets: 1x mass imbalance, n x an n-blade PDC bit, 3x the axial excitation of a
  // roller-cone bit
  const preset = el("select", { "aria-label": "excitation preset" }, el("option", { value: "", text: "presets…" }),
    ...[["1", "1× mass imbalance"], ["1, 3", "1× imbalance + 3× roller cone"], ...[3, 4, 5, 6, 7, 8].map((n) => ["1, " + n, "1× imbalance + " + n + "× " + n + "-blade bit"])]
      .map(([v, t]) => el("option", { value: v, text: t })));
  preset.addEventListener("change", () => { if (preset.value) { orders.value = preset.value; draw(); } });
  ctl.append(el("label", {}, "excitation orders ", orders), preset, el("label", {}, "margin ± ", margin, " %"));
  area.append(ctl);
  const out = el("div");
  area.append(out);
  const draw = () => {
    out.replaceChildren();
    const ords = orders.value.split(/[ ,]+/).map(Number).filter((v) => v > 0);
    const mg = Math.max(0, Number(margin.value) || 0) / 100;
    const crit = [];
    for (const c of curves) for (const k of ords) {
      for (let i = 0; i + 1 < x.length; i++) {
        const g0 = c.frequency_hz[i] - k * x[i] / 60, g1 = c.frequency_hz[i + 1] - k * x[i + 1] / 60;
        if (g0 === 0 || g0 * g1 < 0) {
          const rc = x[i] + (x[i + 1] - x[i]) * (g0 / (g0 - g1));
          crit.push({ rpm: rc, mode: c.mode + (c.whirl ? " " + c.whirl : ""), order: k });
        }
      }
    }
    // crossings of modes at the same rpm (a forward/backward pair at low speed) listed once
    crit.sort((a, b) => a.rpm - b.rpm);
    for (let i = crit.length - 1; i > 0; i--)
      if (crit[i].order === crit[i - 1].order && Math.abs(crit[i].rpm - crit[i - 1].rpm) <= 2e-3 * Math.abs(crit[i].rpm)) {
        crit[i - 1].mode = crit[i - 1].mode + "," + crit[i].mode;
        crit.splice(i, 1);
      }
    const bands = crit.map((c) => [c.rpm * (1 - mg), c.rpm * (1 + mg)]);
    const exc = ords.map((k) => ({ label: k + "× rpm", data: x.map((r) => k * r / 60), dash: [6, 4], color: "#888" }));
    // the modes set the frequency range; the excitation lines are cut at its top
    let fmax = 0;
    for (const c of curves) for (const v of c.frequency_hz) if (isFinite(v)) fmax = Math.max(fmax, v);
    linePlot(out, "Campbell diagram", x, [...series, ...exc], { xlabel: "rotation speed (rpm)", ylabel: "whirl frequency (Hz)", bands, yrange: [0, 1.15 * fmax || 1] });
    safeWindow(out, x[0], x[x.length - 1], bands, crit);
  };
  orders.addEventListener("change", draw);
  margin.addEventListener("change", draw);
  draw();
}
export function safeWindow(area, lo, hi, bands, crit) {
  const { fig, cap } = plotBox(area, "Safe rpm windows");
  const W = 760, H = 70, pad = 40;
  const c = el("canvas", { width: W, height: H, role: "img", "aria-label": "safe rpm window chart" });
  fig.append(c);
  const ctx = c.getContext("2d");
  const X = (r) => pad + (r - lo) / ((hi - lo) || 1) * (W - 2 * pad);
  ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, W, H);
  ctx.fillStyle = "#cfe8d5"; ctx.fillRect(X(lo), 12, X(hi) - X(lo), 26);
  ctx.fillStyle = "#e7a59d";
  for (const [a, b] of bands) { const x0 = X(Math.max(lo, a)), x1 = X(Math.min(hi, b)); if (x1 > x0) ctx.fillRect(x0, 12, x1 - x0, 26); }
  ctx.fillStyle = "#333"; ctx.font = "11px system-ui, sans-serif"; ctx.textAlign = "center";
  const step = niceStep((hi - lo) / 8);
  for (let r = Math.ceil(lo / step) * step; r <= hi + 1e-9; r += step) { ctx.fillRect(X(r), 38, 1, 4); ctx.fillText(fmt(r, 4), X(r), 54); }
  ctx.fillText("rotation speed (rpm) (green: safe, red: within the margin of a mode crossing)", W / 2, H - 2);
  markFigure(fig, "rotation speed (rpm)", "band (safe / avoid)", 1, 1);
  pngButton(cap, () => c, "safe rpm windows");
  // safe intervals as text
  const merged = bands.map((b) => [Math.max(lo, b[0]), Math.min(hi, b[1])]).filter((b) => b[1] > b[0]).sort((a, b) => a[0] - b[0]);
  const safe = [];
  let s = lo;
  for (const [a, b] of merged) { if (a > s) safe.push([s, a]); s = Math.max(s, b); }
  if (s < hi) safe.push([s, hi]);
  area.append(el("p", { class: "safe-list", text: "Safe rpm: " + (safe.map(([a, b]) => fmt(a, 4) + "–" + fmt(b, 4)).join(", ") || "none") +
    ". Critical: " + (crit.map((k) => fmt(k.rpm, 4) + " (mode" + (String(k.mode).includes(",") ? "s " : " ") + k.mode + ", " + k.order + "×)").join(", ") || "none") + "." }));
}
