// static/js/headline.js: the one-line headline of a result (the history, the batch list, the
// report): the numbers api/kinds.c names as each kind's batch headlines, in the chosen units.
import { fmt } from "./dom.js";
import { dispUnit, toDisp, conv, ratioUnit } from "./units.js";

const maxAbs = (a) => (Array.isArray(a) ? a.reduce((m, v) => (typeof v === "number" && Math.abs(v) > m ? Math.abs(v) : m), 0) : null);
const len = (v) => fmt(toDisp(v, Math.abs(v) < 1 ? "diameter" : "length"), 4) + " " + dispUnit(Math.abs(v) < 1 ? "diameter" : "length");
const whirl = (s) => (s ? [s.regime, typeof s.whirl_speed_hz === "number" ? "whirl " + fmt(s.whirl_speed_hz, 4) + " Hz" : null,
  typeof s.whirl_radius_m === "number" ? "radius " + len(s.whirl_radius_m) : null].filter(Boolean).join(", ") : "");

// kind -> result -> text (empty when the result lacks the fields)
const HEADLINES = {
  modal: (r) => (r.modes && r.modes[0] ? "f1 " + r.modes[0].frequency_hz.toFixed(3) + " Hz, " + r.modes.length + " modes" : ""),
  "campbell.lateral": (r) => (typeof r.first_critical_rpm === "number" ? "first critical " + fmt(r.first_critical_rpm, 4) + " rpm"
    : r.curves && r.curves[0] ? "f1 " + fmt(r.curves[0].frequency_hz[0], 4) + " Hz at the start of the sweep" : ""),
  critical_speeds: (r) => (typeof r.first_critical_rpm === "number" ? "first critical " + fmt(r.first_critical_rpm, 4) + " rpm" : "no critical speed in range") +
    (typeof r.safe_windows === "number" ? ", " + r.safe_windows + " safe window" + (r.safe_windows === 1 ? "" : "s") + " at all WOBs" : ""),
  buckling: (r) => (r.critical_loads && r.critical_loads[0] ? "first critical load " + fmt(toDisp(r.critical_loads[0].load_n, "force"), 4) + " " + dispUnit("force") : ""),
  "response.frequency": (r) => {
    if (!Array.isArray(r.magnitude)) return "";
    const m = maxAbs(r.magnitude), i = r.magnitude.findIndex((v) => Math.abs(v) === m);
    const u = r.field !== "torsional" && r.quantity === "displacement" ? ratioUnit("diameter", "small_force") : { unit: (r.units && r.units.magnitude) || "", f: 1 };
    return "peak |H| " + fmt(m * u.f, 4) + " " + u.unit + " at " + fmt(r.frequency_hz[i], 4) + " Hz";
  },
  "response.time": (r) => {
    if (!Array.isArray(r.value)) return "";
    const q = { m: "diameter", N: "small_force", "m/s": "velocity", "N*m": "torque" }[r.units && r.units.value];
    const u = q && (r.field !== "torsional" || q === "torque") ? conv(q) : { unit: (r.units && r.units.value) || "", f: 1 };
    return "max |" + (r.quantity || "value") + "| " + fmt(maxAbs(r.value) * u.f, 4) + " " + u.unit;
  },
  shock_absorber: (r) => (Array.isArray(r.cases) ? r.cases.length + " cases" + (r.design && r.design.feasible ? ", design found" : "") : ""),
  "identify.surface": (r) => (Array.isArray(r.bit_force) ? "max |bit force| " + fmt(toDisp(maxAbs(r.bit_force), "force"), 4) + " " + dispUnit("force") : ""),
  "whirl.kinematics": (r) => (typeof r.hole_lobes === "number" ? fmt(r.hole_lobes, 4) + " hole lobes, " + (r.regime || "") : ""),
  "whirl.lumped": (r) => whirl(r.simulation),
  "whirl.fem": (r) => whirl(r.simulation || r),
  "identify.whirl": (r) => whirl(r),
  "torsional.stick_slip": (r) => (r.regime ? r.regime + ", severity " + fmt(r.stick_slip_severity, 3) : ""),
};
export function headlineOf(kind, res) {
  const f = HEADLINES[kind] || (kind.startsWith("modal.") ? HEADLINES.modal : null);
  const w = res && Array.isArray(res.warnings) && res.warnings.length ? " ⚠ " + res.warnings.length + " warning" + (res.warnings.length > 1 ? "s" : "") : "";
  try { return f && res ? f(res) + w : ""; } catch (e) { return ""; }
}
