// static/js/shock.js: shock_absorber: the bit transfer functions of each case with
// the operating excitation band shaded.
import { el, fmt, niceStep } from "./dom.js";
import { dispUnit, toDisp, factorOf, unitSystem, ratioUnit, conv } from "./units.js";
import { linePlot, orbitPlot, plotBox, pngButton, kvTable, kvConvert, scalarsOf, nestedTables, normShape, renderGeneric, COLORS, forceU, lenU, fDisp } from "./plots.js";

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
  // the design in the chosen units: the sub's stiffness and damping, the peaks per unit force
  const d = res.design;
  if (d && typeof d === "object") {
    const dc = conv("damping"), sm = d.summary || {};
    const rows = [["feasible", d.feasible], ["stiffness (" + ku.unit + ")", typeof d.stiffness === "number" ? d.stiffness * ku.f : d.stiffness],
      ["damping (" + dc.unit + ")", typeof d.damping === "number" ? d.damping * dc.f : d.damping], ["evaluations", d.evaluations]];
    for (const [k, v] of Object.entries(sm)) {
      if (typeof v !== "number") continue;
      if (k === "peak_bit_displacement") rows.push(["peak bit displacement per unit force (" + cu.unit + ")", v * cu.f]);
      else if (k === "peak_bit_force") rows.push(["peak bit force per unit displacement (" + ku.unit + ")", v * ku.f]);
      else rows.push(kvConvert(k, v));
    }
    kvTable(area, rows.filter(([, v]) => v !== undefined), "design (the sub that minimises the band-averaged bit force)");
  }
  nestedTables(area, Object.fromEntries(Object.entries(res).filter(([k]) => k !== "design")));
}
