// static/js/response.js: response.frequency (magnitude and phase) and response.time.
import { el, fmt, niceStep } from "./dom.js";
import { dispUnit, toDisp, factorOf, unitSystem } from "./units.js";
import { linePlot, orbitPlot, plotBox, pngButton, kvTable, scalarsOf, nestedTables, normShape, renderGeneric, COLORS, forceU, lenU, fDisp } from "./plots.js";

export function renderFreqResp(res, area) {
  kvTable(area, scalarsOf(res));
  linePlot(area, "Transfer function magnitude", res.frequency_hz, [{ label: "|H|", data: res.magnitude }], { xlabel: "frequency (Hz)", ylabel: "magnitude" + (res.units && res.units.magnitude ? " (" + res.units.magnitude + ")" : ""), logx: true, logy: true });
  if (res.phase_rad) linePlot(area, "Transfer function phase", res.frequency_hz, [{ label: "phase (deg)", data: res.phase_rad.map((p) => p * 180 / Math.PI) }], { xlabel: "frequency (Hz)", ylabel: "phase (deg)", logx: true });
}
export function renderTimeResp(res, area) {
  kvTable(area, scalarsOf(res));
  linePlot(area, "Time response", res.time_s, [{ label: "value", data: res.value }], { xlabel: "time (s)", ylabel: "value (SI)" });
}
