// static/js/shock.js: shock_absorber: the bit transfer functions of each case with
// the operating excitation band shaded.
import { el, fmt, niceStep } from "./dom.js";
import { dispUnit, toDisp, factorOf, unitSystem, ratioUnit, conv } from "./units.js";
import { linePlot, orbitPlot, plotBox, pngButton, kvTable, scalarsOf, nestedTables, normShape, renderGeneric, COLORS, forceU, lenU, fDisp } from "./plots.js";

export function renderShock(res, area) {
  const cases = res.cases || [];
  kvTable(area, scalarsOf(res));
  if (!cases.length) return;
  // the operating excitation band (order x rpm range) shaded
  const bands = Array.isArray(res.band_hz) && res.band_hz.length === 2 ? [res.band_hz] : null;
  if (bands) area.append(el("p", { class: "muted", text: "Shaded: the operating excitation band " + fmt(res.band_hz[0], 4) + "–" + fmt(res.band_hz[1], 4) + " Hz." }));
  // compliance m/N -> in/lbf and stiffness N/m -> lbf/in in oilfield
  const cu = ratioUnit("diameter", "small_force"), ku = conv("stiffness");
  linePlot(area, "Bit displacement per unit bit force", cases[0].frequency_hz, cases.map((c) => ({ label: c.name, data: c.bit_displacement.map((v) => v * cu.f) })),
    { xlabel: "frequency (Hz)", ylabel: "|x/F| (" + cu.unit + ")", logx: true, logy: true, bands });
  linePlot(area, "Bit force per unit bit displacement", cases[0].frequency_hz, cases.map((c) => ({ label: c.name, data: c.bit_force.map((v) => v * ku.f) })),
    { xlabel: "frequency (Hz)", ylabel: "|F/x| (" + ku.unit + ")", logx: true, logy: true, bands });
  nestedTables(area, res);
}
