// static/js/response.js: response.frequency (magnitude and phase) and response.time, in the
// chosen unit system: the quantity's unit comes from the result (`units`, `quantity`, `field`).
import { conv } from "./units.js";
import { linePlot, kvTable, scalarsOf, note } from "./plots.js";

// The shown unit of a response quantity: {name, unit, f} with shown = SI * f. Axial and
// lateral: displacement m, velocity m/s, acceleration m/s2, force N; torsional: rad, rad/s,
// rad/s2, N*m. `per` divides by the input (a transfer function: per N or per N*m).
function quantityUnit(res, per) {
  const tors = res.field === "torsional";
  const q = res.quantity || "value";
  let u;
  if (q === "displacement") u = tors ? { unit: "rad", f: 1 } : conv("diameter");
  else if (q === "velocity") u = tors ? { unit: "rad/s", f: 1 } : conv("velocity");
  else if (q === "acceleration") u = tors ? { unit: "rad/s2", f: 1 } : { unit: "m/s2", f: 1 };
  else if (q === "force") u = tors ? conv("torque") : conv("small_force");
  else u = { unit: (res.units && res.units.value) || "SI", f: 1 };
  if (per) {
    const inp = tors ? conv("torque") : conv("small_force");
    u = { unit: u.unit + "/" + inp.unit, f: u.f / inp.f };
  }
  return { name: (tors ? "torsional " : res.field ? res.field + " " : "") + q, ...u };
}
export function renderFreqResp(res, area) {
  kvTable(area, scalarsOf(res));
  const known = ["displacement", "velocity", "acceleration", "force"].includes(res.quantity);
  const u = known ? quantityUnit(res, true) : { name: "magnitude", unit: (res.units && res.units.magnitude) || "SI", f: 1 };
  linePlot(area, "Transfer function magnitude: " + u.name + " at " + ((res.output && res.output.at) || "?") + " per force at " + ((res.input && res.input.at) || "?"),
    res.frequency_hz, [{ label: "|H| (" + u.unit + ")", data: (res.magnitude || []).map((v) => v * u.f) }],
    { xlabel: "frequency (Hz)", ylabel: "|H| (" + u.unit + ")", logx: true, logy: true });
  if (res.phase_rad) linePlot(area, "Transfer function phase", res.frequency_hz, [{ label: "phase (deg)", data: res.phase_rad.map((p) => p * 180 / Math.PI) }], { xlabel: "frequency (Hz)", ylabel: "phase (deg)", logx: true });
}
export function renderTimeResp(res, area) {
  kvTable(area, scalarsOf(res).filter(([k]) => k !== "quantity" && k !== "field"));
  const u = quantityUnit(res, false);
  if (!res.quantity) note(area, "The result does not name its quantity; the values are drawn in the unit the result gives.");
  linePlot(area, "Time response: " + u.name + " at " + ((res.output && res.output.at) || "?"), res.time_s,
    [{ label: u.name + " (" + u.unit + ")", data: (res.value || []).map((v) => v * u.f) }], { xlabel: "time (s)", ylabel: u.name + " (" + u.unit + ")" });
}
