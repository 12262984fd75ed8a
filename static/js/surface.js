// static/js/surface.js: identify.surface: the identified bit force and displacement
// (or torque and angle), the unreliable end of the record shaded.
import { el, fmt, niceStep } from "./dom.js";
import { dispUnit, toDisp, factorOf, unitSystem, conv } from "./units.js";
import { linePlot, orbitPlot, plotBox, pngButton, kvTable, scalarsOf, nestedTables, normShape, renderGeneric, COLORS, forceU, lenU, fDisp } from "./plots.js";

export function renderIdSurface(res, area) {
  kvTable(area, scalarsOf(res));
  const t = res.time_s || [];
  const until = typeof res.reliable_until_s === "number" ? res.reliable_until_s : Infinity;
  const bands = until < t[t.length - 1] ? [[until, t[t.length - 1]]] : null;
  if (bands) area.append(el("p", { class: "muted", text: "Shaded: after " + fmt(until, 4) + " s the identification is not reliable (end of the record)." }));
  // y range from the 0.5 % and 99.5 % quantiles of the reliable part: the FFT-based
  // identification rings at the ends of a record, which would flatten the rest
  const range = (a) => {
    const v = a.filter((x, i) => t[i] <= until && isFinite(x)).sort((p, q) => p - q);
    if (!v.length) return undefined;
    const lo = v[Math.floor(0.005 * (v.length - 1))], hi = v[Math.ceil(0.995 * (v.length - 1))];
    const pad = (hi - lo) * 0.15 || Math.abs(hi) * 0.1 || 1;
    return [lo - pad, hi + pad];
  };
  const tors = res.field === "torsional";
  const tq = conv("torque");
  const f = (res.bit_force || []).map((v) => (tors ? v * tq.f : fDisp(v)));
  const fu = tors ? tq.unit : forceU();
  linePlot(area, tors ? "Identified bit torque" : "Identified bit force", t, [{ label: (tors ? "bit torque (" : "bit force (") + fu + ")", data: f }],
    { xlabel: "time (s)", ylabel: (tors ? "bit torque (" : "bit force (") + fu + ")", bands, yrange: range(f) });
  const du = dispUnit("diameter");
  const d = (res.bit_displacement || []).map((v) => (tors ? v : v / factorOf("length", du)));
  linePlot(area, tors ? "Identified bit angle" : "Identified bit displacement", t, [{ label: tors ? "bit angle (rad)" : "bit displacement (" + du + ")", data: d }],
    { xlabel: "time (s)", ylabel: tors ? "bit angle (rad)" : "bit displacement (" + du + ")", bands, yrange: range(d) });
}
