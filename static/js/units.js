// static/js/units.js: units (DESIGN 5.1). The factors are the server's: GET /api/v1/units,
// generated from api/units.c, fetched once at start (loadUnits). What this module keeps is
// presentation: which unit each kind of field shows in the SI and the oilfield system.
import { fmt } from "./dom.js";

// dimension -> {unit name -> SI factor}; dimension -> its SI unit; unit name -> dimensions
let FACTORS = {};
let SI = {};
let DIMS_OF = {};

// quantity -> [dimension (api/units.c key), SI display unit, oilfield display unit]
const QTY = {
  length: ["length", "m", "ft"], diameter: ["length", "mm", "in"], mass: ["mass", "kg", "lbm"], force: ["force", "kN", "klbf"],
  modulus: ["pressure", "GPa", "ksi"], density: ["density", "kg/m3", "lbm/ft3"], mud_density: ["density", "kg/m3", "ppg"],
  stiffness: ["stiffness", "N/m", "lbf/in"], damping: ["damping", "N*s/m", "lbf*s/in"],
  dist_damping: ["distributed_damping", "N*s/m2", "lbf*s/ft2"], inertia: ["inertia", "kg*m2", "lbm*ft2"],
  rot_stiffness: ["rotational_stiffness", "N*m/rad", "lbf*ft/rad"], rot_damping: ["rotational_damping", "N*m*s/rad", "lbf*ft*s/rad"],
  viscosity: ["viscosity", "cP", "cP"], ratio: [null, "", ""],
  torque: ["torque", "N*m", "lbf*ft"], velocity: ["velocity", "m/s", "ft/s"], small_force: ["force", "N", "lbf"],
  // quantities of the analysis parameters, sent as "<number> <unit>" in the shown unit
  p_length: ["length", "m", "ft"], p_small: ["length", "mm", "in"], p_force: ["force", "N", "lbf"], p_mass: ["mass", "kg", "lbm"],
  p_stiffness: ["stiffness", "N/m", "lbf/in"], p_damping: ["damping", "N*s/m", "lbf*s/in"], p_freq: ["frequency", "Hz", "Hz"],
  p_rpm: ["frequency", "rpm", "rpm"], p_time: ["time", "s", "s"], p_angle: ["angle", "deg", "deg"], p_velocity: ["velocity", "m/s", "ft/s"],
};

// Fetches the server's unit table; resolves to null, or to an error text when it cannot.
export async function loadUnits(api) {
  const r = await api("/api/v1/units");
  if (r.status !== 200 || !r.body || !Array.isArray(r.body.units)) return "units: HTTP " + r.status;
  FACTORS = {}; SI = {}; DIMS_OF = {};
  for (const d of r.body.dimensions || []) { SI[d.dimension] = d.si; FACTORS[d.dimension] = {}; }
  for (const u of r.body.units) {
    (FACTORS[u.dimension] = FACTORS[u.dimension] || {})[u.name] = u.factor;
    (DIMS_OF[u.name] = DIMS_OF[u.name] || []).push(u.dimension);
  }
  return null;
}

export let unitSystem = "si";
export function setUnitSystem(sys) { unitSystem = sys === "oilfield" ? "oilfield" : "si"; }

// The server's spelling: runs of spaces are '*', '^' is dropped ("N s/m" = "N*s/m").
const norm = (u) => u.replace(/\^/g, "").replace(/\s*\*\s*|\s+/g, "*");
export const dimOf = (q) => (q && QTY[q] ? QTY[q][0] : null);
export const siUnit = (dim) => SI[dim];
export const dimsOfUnit = (u) => DIMS_OF[norm(u)] || [];
export const isUnit = (u) => dimsOfUnit(u).length > 0;
export const factorOf = (dim, u) => (FACTORS[dim] || {})[norm(u)];
export const dispUnit = (q) => (q && QTY[q] ? QTY[q][unitSystem === "si" ? 1 : 2] : "");

// Parse "<number> <unit>" or a bare number (in `unitForBare`, else the shown unit) to SI;
// returns {si} or {error}.
export function parseQuantity(text, q, unitForBare) {
  const s = String(text).trim();
  if (s === "") return { si: null };
  const m = /^([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*)$/.exec(s);
  if (!m) return { error: "not a number" };
  const v = Number(m[1]);
  const u = m[2].trim();
  const dim = dimOf(q);
  if (!dim) return u ? { error: "no unit expected" } : { si: v };
  if (!u) return { si: v * factorOf(dim, unitForBare !== undefined ? unitForBare : dispUnit(q)) };
  if (!isUnit(u)) return { error: "unknown unit " + u };
  const f = factorOf(dim, u);
  if (f === undefined) return { error: "unit " + u + " is not a " + q.replace("_", " ") };
  return { si: v * f };
}
export const toDisp = (si, q) => (dimOf(q) ? si / factorOf(dimOf(q), dispUnit(q)) : si);
export const fromSIstr = (si, q) => fmt(toDisp(si, q), 6);
// A parameter's value as the server takes it: 12 digits in the shown unit.
export const qString = (si, q) => Number(toDisp(si, q).toPrecision(12)) + " " + dispUnit(q);
// A ratio of two quantities (compliance m/N -> in/lbf, m/N -> in/lbf): {unit, f} with
// shown = SI value * f; built from the server's factors (there is no compliance unit).
export function ratioUnit(qa, qb) {
  const fa = factorOf(dimOf(qa), dispUnit(qa)), fb = factorOf(dimOf(qb), dispUnit(qb));
  return { unit: dispUnit(qa) + "/" + dispUnit(qb), f: fb / fa };
}
// {unit, f}: the shown unit of a quantity and the factor from SI to it.
export function conv(q) { const d = dimOf(q); return { unit: dispUnit(q), f: d ? 1 / factorOf(d, dispUnit(q)) : 1 }; }
