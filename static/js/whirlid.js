// static/js/whirlid.js: identify.whirl: the estimates, the hole centre seen from the
// bit, the spectrum of the result and the estimates window by window.
import { el, fmt, niceStep } from "./dom.js";
import { dispUnit, toDisp, factorOf, unitSystem } from "./units.js";
import { linePlot, orbitPlot, plotBox, pngButton, kvTable, scalarsOf, nestedTables, normShape, renderGeneric, COLORS, forceU, lenU, fDisp } from "./plots.js";

export function renderIdWhirl(res, area) {
  kvTable(area, scalarsOf(res));
  const du = dispUnit("diameter");
  const s = 1 / factorOf("length", du);
  const hc = res.hole_centre, ta = res.time_average;
  const paths = [];
  if (hc && Array.isArray(hc.x_m)) paths.push({ x: hc.x_m, y: hc.y_m, label: "hole centre", color: "#b8c4cf" });
  if (ta && Array.isArray(ta.x_m)) paths.push({ x: ta.x_m, y: ta.y_m, label: "average of " + (ta.periods || "?") + " periods", color: COLORS[0] });
  if (paths.length) orbitPlot(area, "Hole centre seen from the bit", paths, s, du);
  const sp = res.spectrum;
  if (sp && Array.isArray(sp.frequency_hz) && Array.isArray(sp.psd)) {
    // the band holding the lines: 1.5 times the highest frequency above 1 % of the peak, and
    // at least twice the hitting frequency
    const peak = Math.max(...sp.psd.filter((v) => typeof v === "number" && isFinite(v)));
    let fm = 2 * (sp.hitting_frequency_hz || 0);
    sp.frequency_hz.forEach((f, i) => { if (sp.psd[i] > 0.01 * peak) fm = Math.max(fm, 1.5 * f); });
    const keep = sp.frequency_hz.map((f) => !(fm > 0) || f <= fm);
    linePlot(area, "Spectrum: " + (sp.of || "psd"), sp.frequency_hz.filter((_, i) => keep[i]),
      [{ label: "psd" + (sp.hitting_frequency_hz ? ", hitting at " + fmt(sp.hitting_frequency_hz, 4) + " Hz" : ""), data: sp.psd.filter((_, i) => keep[i]) }],
      { xlabel: "frequency (Hz)", ylabel: "psd" });
  }
  const w = res.windows;
  if (Array.isArray(w) && w.length) {
    linePlot(area, "Whirl speed and rotation speed by window", w.map((x) => (x.t_start_s + x.t_end_s) / 2),
      [{ label: "whirl speed (Hz)", data: w.map((x) => x.whirl_speed_hz), points: true }, { label: "rotation speed (Hz)", data: w.map((x) => x.rotation_speed_hz), points: true }],
      { xlabel: "time (s)", ylabel: "Hz" });
  }
}
