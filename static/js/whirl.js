// static/js/whirl.js: whirl.lumped, whirl.fem (orbit, trajectory, whirl speed, and the
// spectrum of the steady orbit as the result carries it) and whirl.kinematics (cutter paths).
import { fmt } from "./dom.js";
import { dispUnit, factorOf } from "./units.js";
import { linePlot, orbitPlot, kvTable, scalarsOf, COLORS } from "./plots.js";

// Whirl speed over time: derivative of the unwrapped angle of the hole-centre position.
function whirlSpeed(t, x, y) {
  const ts = [], ws = [];
  let prev = null, acc = 0;
  const ang = [];
  for (let i = 0; i < t.length; i++) {
    const a = Math.atan2(y[i], x[i]);
    if (prev !== null) { let d = a - prev; while (d > Math.PI) d -= 2 * Math.PI; while (d < -Math.PI) d += 2 * Math.PI; acc += d; }
    prev = a; ang.push(acc);
  }
  const step = Math.max(1, Math.floor(t.length / 300));
  for (let i = step; i < t.length; i += step) {
    const dt = t[i] - t[i - step];
    if (dt > 0) { ts.push((t[i] + t[i - step]) / 2); ws.push((ang[i] - ang[i - step]) / (2 * Math.PI * dt)); }
  }
  return { t: ts, w: ws };
}
// The spectrum the result carries (simulation.spectrum: two-sided Welch PSD of x + i y over
// the steady window, m^2/Hz), shown in the band holding its lines: 1.5 times the highest
// |frequency| above 1 % of the peak.
function orbitSpectrumPlot(area, sp) {
  if (!sp || !Array.isArray(sp.frequency_hz) || !Array.isArray(sp.psd_m2_hz) || !sp.psd_m2_hz.length) return;
  const du = dispUnit("diameter"), s2 = Math.pow(1 / factorOf("length", du), 2);
  const psd = sp.psd_m2_hz, f = sp.frequency_hz;
  const peak = Math.max(...psd.filter((v) => typeof v === "number" && isFinite(v)));
  let fm = 0;
  f.forEach((v, i) => { if (psd[i] > 0.01 * peak) fm = Math.max(fm, Math.abs(v)); });
  fm = 1.5 * fm || Infinity;
  const keep = f.map((v) => Math.abs(v) <= fm);
  linePlot(area, "Spectrum of the steady orbit (x + iy): forward > 0, backward < 0", f.filter((_, i) => keep[i]),
    [{ label: "PSD (" + du + "²/Hz)", data: psd.filter((_, i) => keep[i]).map((v) => v * s2) }], { xlabel: "frequency (Hz)", ylabel: du + "²/Hz" });
}
export function renderWhirlSim(area, sim, title, radius) {
  if (!sim || !sim.time_s) return;
  kvTable(area, scalarsOf(sim), title);
  const du = dispUnit("diameter");
  const s = 1 / factorOf("length", du);
  const w0 = typeof sim.window_start_s === "number" ? sim.time_s.findIndex((v) => v >= sim.window_start_s) : -1;
  const paths = [{ x: sim.x_m, y: sim.y_m, label: w0 > 0 ? "transient" : "bit centre", circle: radius, color: w0 > 0 ? "#b8c4cf" : null }];
  if (w0 > 0) paths.push({ x: sim.x_m.slice(w0), y: sim.y_m.slice(w0), label: "steady (from " + fmt(sim.window_start_s, 3) + " s)", color: COLORS[0] });
  orbitPlot(area, "Whirl orbit (" + title + ")", paths, s, du);
  linePlot(area, "Hole-centre trajectory against time", sim.time_s, [{ label: "x (" + du + ")", data: sim.x_m.map((v) => v * s) }, { label: "y (" + du + ")", data: sim.y_m.map((v) => v * s) }], { xlabel: "time (s)", ylabel: du });
  const ws = whirlSpeed(sim.time_s, sim.x_m, sim.y_m);
  linePlot(area, "Whirl speed over time", ws.t, [{ label: "whirl speed (Hz), negative backward", data: ws.w }], { xlabel: "time (s)", ylabel: "Hz" });
  orbitSpectrumPlot(area, sim.spectrum);
}
export function renderWhirlLumped(res, area) {
  if (res.closed_form) kvTable(area, scalarsOf(res.closed_form), "closed form (eq. 5.35-5.40)");
  renderWhirlSim(area, res.simulation, "simulation", res.simulation && res.simulation.clearance_m);
}
export function renderWhirlFem(res, area) {
  kvTable(area, scalarsOf(res));
  renderWhirlSim(area, res.simulation || res, "simulation");
}
export function renderKinematics(res, area) {
  kvTable(area, scalarsOf(res));
  const du = dispUnit("diameter"), f = factorOf("length", du);
  orbitPlot(area, "Cutter paths on the hole bottom", (res.paths || []).map((p) => ({ x: p.x_m, y: p.y_m, label: "r = " + fmt(p.cutter_radius_m / f, 4) + " " + du })), 1 / f, du);
}
