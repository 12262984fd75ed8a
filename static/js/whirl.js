// static/js/whirl.js: whirl.lumped, whirl.fem (orbit, trajectory, whirl speed, and the
// spectrum of the steady orbit as the result carries it) and whirl.kinematics (cutter paths).
import { fmt } from "./dom.js";
import { dispUnit, factorOf, toDisp, parseQuantity, siUnit, dimOf } from "./units.js";
import { linePlot, orbitPlot, kvTable, scalarsOf, COLORS, note } from "./plots.js";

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
    [{ label: "PSD (" + du + "²/Hz)", data: psd.filter((_, i) => keep[i]).map((v) => v * s2) }],
    { xlabel: "frequency (Hz): backward < 0 < forward", ylabel: "PSD (" + du + "²/Hz)", logy: true });
}
// A quantity of the request (SI number or "<number> <unit>") in SI, or null.
function reqQty(v, q) {
  if (typeof v === "number") return v;
  if (typeof v !== "string") return null;
  const r = parseQuantity(v, q, siUnit(dimOf(q)));
  return r.error || r.si === null ? null : r.si;
}
// The hole geometry of a whirl result: {clearance, hole, bit} in m (null when unknown) and
// where it came from: the result (clearance_m, hole_radius_m) first, else the request the job
// ran with (whirl.lumped: params.clearance, params.bit_radius; whirl.fem: params.contact).
export function holeGeometry(sim, kind, request) {
  const p = (request && request.params) || {};
  const src = kind === "whirl.fem" ? p.contact || {} : p;
  let clearance = typeof sim.clearance_m === "number" ? sim.clearance_m : null, from = "result";
  let hole = typeof sim.hole_radius_m === "number" ? sim.hole_radius_m : null;
  const bitR = reqQty(kind === "whirl.fem" ? src.disk_radius : src.bit_radius, "p_small");
  if (clearance === null) { clearance = reqQty(src.clearance, "p_small"); from = clearance === null ? null : "request"; }
  if (hole === null && clearance !== null && bitR !== null) hole = bitR + clearance;
  return { clearance, hole, bit: hole !== null && clearance !== null ? hole - clearance : bitR, from };
}
export function renderWhirlSim(area, sim, title, kind, request, warnings) {
  if (!sim || !sim.time_s) return;
  kvTable(area, scalarsOf(sim), title);
  const du = dispUnit("diameter");
  const s = 1 / factorOf("length", du);
  const geo = holeGeometry(sim, kind, request);
  const w0 = typeof sim.window_start_s === "number" ? sim.time_s.findIndex((v) => v >= sim.window_start_s) : -1;
  const paths = [{ x: sim.x_m, y: sim.y_m, label: w0 > 0 ? "transient" : "bit centre", color: w0 > 0 ? "#b8c4cf" : null }];
  if (w0 > 0) paths.push({ x: sim.x_m.slice(w0), y: sim.y_m.slice(w0), label: "steady (from " + fmt(sim.window_start_s, 3) + " s)", color: COLORS[0] });
  // the bit centre's limit: the clearance circle; beyond it the bit is in the wall
  const circles = [];
  if (geo.clearance !== null) circles.push({ r: geo.clearance, label: "clearance (wall contact)", color: "#c0392b", dash: [5, 3] });
  if (geo.from === null) note(area, "Neither the result nor the request gives the clearance: the orbit is drawn without the wall.");
  else if (geo.from === "request") note(area, "The clearance circle is the request's clearance (this server's result does not carry clearance_m).");
  orbitPlot(area, "Bit-centre orbit (" + title + ")", paths, s, du, { circles, xlabel: "x, bit centre (" + du + ")", ylabel: "y, bit centre (" + du + ")" });
  // the hole and the bit to scale: the orbit is the bit centre inside the hole
  if (geo.hole !== null && geo.bit !== null) {
    const n = sim.x_m.length - 1;
    const lenU = dispUnit("diameter");
    orbitPlot(area, "Hole cross-section to scale: hole, bit at the last sample, bit-centre path", [{ x: sim.x_m.slice(Math.max(0, w0)), y: sim.y_m.slice(Math.max(0, w0)), label: "bit-centre path", color: COLORS[0] }],
      s, lenU, { circles: [{ r: geo.hole, label: "hole", color: "#39424a" }, { r: geo.bit, cx: sim.x_m[n], cy: sim.y_m[n], label: "bit at " + fmt(sim.time_s[n], 4) + " s", color: "#d68910" }],
        xlabel: "x (" + lenU + ")", ylabel: "y (" + lenU + ")" });
  } else note(area, "The hole radius is not known (no hole_radius_m in the result and no bit or disk radius in the request): no cross-section to scale.");
  const rmax = sim.x_m.reduce((m, x, i) => { const r = Math.hypot(x, sim.y_m[i]); return isFinite(r) && r > m ? r : m; }, 0);
  const warned = [...(warnings || []), ...(sim.warnings || [])].some((w) => w && w.code === "contact_too_soft");
  if (geo.clearance !== null && rmax > geo.clearance * 1.10 && !warned)
    note(area, "The orbit reaches " + fmt(rmax * s, 4) + " " + du + " in a " + fmt(geo.clearance * s, 4) + " " + du + " clearance: the bit goes " + fmt(100 * (rmax / geo.clearance - 1), 3) + " % of the clearance into the wall (the contact stiffness is too soft for the answer to be physical).");
  if (typeof sim.samples_per_whirl_cycle === "number" && sim.samples_per_whirl_cycle < 32)
    note(area, "The orbit is drawn from " + fmt(sim.samples_per_whirl_cycle, 3) + " samples per whirl cycle: its corners are the sampling, not the motion.");
  linePlot(area, "Bit-centre position against time", sim.time_s, [{ label: "x (" + du + ")", data: sim.x_m.map((v) => v * s) }, { label: "y (" + du + ")", data: sim.y_m.map((v) => v * s) }],
    { xlabel: "time (s)", ylabel: "position (" + du + ")" });
  if (Array.isArray(sim.contact_force_n)) {
    const fu = dispUnit("force");
    linePlot(area, "Wall contact force against time", sim.time_s, [{ label: "normal contact force (" + fu + ")", data: sim.contact_force_n.map((v) => toDisp(v, "force")) }],
      { xlabel: "time (s)", ylabel: "contact force (" + fu + ")" });
  } else note(area, "This server's result has no contact force time series (contact_force_n); the peak is in the table when given.");
  const ws = whirlSpeed(sim.time_s, sim.x_m, sim.y_m);
  linePlot(area, "Whirl speed over time", ws.t, [{ label: "whirl speed (Hz), negative backward", data: ws.w }], { xlabel: "time (s)", ylabel: "whirl speed (Hz)" });
  orbitSpectrumPlot(area, sim.spectrum);
}
export function renderWhirlLumped(res, area, h) {
  if (res.closed_form) kvTable(area, scalarsOf(res.closed_form), "closed form (eq. 5.35-5.40)");
  renderWhirlSim(area, res.simulation, "simulation", "whirl.lumped", h && h.request, res.warnings);
}
export function renderWhirlFem(res, area, h) {
  kvTable(area, scalarsOf(res).filter(([k]) => k !== "simulation"));
  renderWhirlSim(area, res.simulation || res, "simulation", "whirl.fem", h && h.request, res.warnings);
}
export function renderKinematics(res, area) {
  kvTable(area, scalarsOf(res));
  const du = dispUnit("diameter"), f = factorOf("length", du);
  orbitPlot(area, "Cutter paths on the hole bottom", (res.paths || []).map((p) => ({ x: p.x_m, y: p.y_m, label: "r = " + fmt(p.cutter_radius_m / f, 4) + " " + du })), 1 / f, du,
    { xlabel: "x, hole frame (" + du + ")", ylabel: "y, hole frame (" + du + ")" });
}
