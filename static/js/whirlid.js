// static/js/whirlid.js: identify.whirl: the estimates; contact sensors: the hole centre seen
// from the bit; accelerometers: the bit-centre acceleration vector in the bit frame and the
// pseudo-trajectory of the averaged period; the two-sided spectrum of the complex bit-frame
// signal (forward > 0, backward < 0) and the estimates window by window.
import { fmt } from "./dom.js";
import { dispUnit, factorOf } from "./units.js";
import { linePlot, orbitPlot, kvTable, scalarsOf, COLORS, note } from "./plots.js";

// The band holding a spectrum's lines: 1.5 times the highest |frequency| above 1 % of the
// peak, and at least twice `fmin`.
function band(f, psd, fmin) {
  const peak = Math.max(...psd.filter((v) => typeof v === "number" && isFinite(v)));
  let fm = 2 * (fmin || 0);
  f.forEach((v, i) => { if (psd[i] > 0.01 * peak) fm = Math.max(fm, 1.5 * Math.abs(v)); });
  return f.map((v) => !(fm > 0) || Math.abs(v) <= fm);
}
export function renderIdWhirl(res, area) {
  kvTable(area, scalarsOf(res));
  const du = dispUnit("diameter");
  const s = 1 / factorOf("length", du);
  const contact = res.method === "contact_sensors" || !!res.hole_centre;
  if (contact) {
    const hc = res.hole_centre, ta = res.time_average;
    const paths = [];
    if (hc && Array.isArray(hc.x_m)) paths.push({ x: hc.x_m, y: hc.y_m, label: "hole centre", color: "#b8c4cf" });
    if (ta && Array.isArray(ta.x_m)) paths.push({ x: ta.x_m, y: ta.y_m, label: "average of " + (ta.periods || "?") + " periods", color: COLORS[0] });
    const circles = typeof res.whirl_radius_m === "number" ? [{ r: res.whirl_radius_m, label: "identified whirl radius", color: "#c0392b", dash: [5, 3] }] : [];
    if (paths.length) orbitPlot(area, "Hole centre seen from the bit (bit frame)", paths, s, du, { circles, xlabel: "x, bit frame (" + du + ")", ylabel: "y, bit frame (" + du + ")" });
  } else {
    // the bit-frame acceleration vector (issue 16 `bit_frame`; older servers: `bit_acceleration`)
    const bf = res.bit_frame && Array.isArray(res.bit_frame.x_m_s2) ? { x: res.bit_frame.x_m_s2, y: res.bit_frame.y_m_s2 }
      : res.bit_acceleration && Array.isArray(res.bit_acceleration.a_xb_m_s2) ? { x: res.bit_acceleration.a_xb_m_s2, y: res.bit_acceleration.a_yb_m_s2 } : null;
    const ta = res.time_average;
    if (bf) {
      const avg = ta && Array.isArray(ta.a_xb_m_s2);
      const paths = [{ x: bf.x, y: bf.y, label: "bit-centre acceleration", color: avg ? "#b8c4cf" : COLORS[0] }];
      if (avg) paths.push({ x: ta.a_xb_m_s2, y: ta.a_yb_m_s2, label: "average of " + (ta.periods || "?") + " periods", color: COLORS[0] });
      orbitPlot(area, "Bit-centre acceleration vector in the bit frame", paths, 1, "m/s²", { xlabel: "a_x, bit frame (m/s²)", ylabel: "a_y, bit frame (m/s²)" });
    } else note(area, "The result has no bit-frame acceleration trace (bit_frame) to draw.");
    const orb = res.orbit && Array.isArray(res.orbit.x_m) ? res.orbit : ta && ta.pseudo_trajectory && Array.isArray(ta.pseudo_trajectory.x_m) ? ta.pseudo_trajectory : null;
    if (orb) orbitPlot(area, "Bit-centre pseudo-trajectory of the averaged period (bit frame)", [{ x: orb.x_m, y: orb.y_m, label: "pseudo-trajectory", color: COLORS[0] }], s, du,
      { circles: typeof res.whirl_radius_m === "number" ? [{ r: res.whirl_radius_m, label: "whirl radius", color: "#c0392b", dash: [5, 3] }] : [],
        xlabel: "x, bit frame (" + du + ")", ylabel: "y, bit frame (" + du + ")" });
    else note(area, "No period could be averaged: no pseudo-trajectory.");
  }
  // two-sided spectrum: the sign of the frequency is the sign of the whirl
  const s2 = res.spectrum_two_sided;
  if (s2 && Array.isArray(s2.frequency_hz) && Array.isArray(s2.psd) && s2.psd.length) {
    const keep = band(s2.frequency_hz, s2.psd, Math.abs(res.rotation_speed_hz || 0));
    const f = s2.frequency_hz.filter((_, i) => keep[i]);
    linePlot(area, "Two-sided spectrum of " + (s2.of || "a_x + i a_y") + ": backward whirl < 0 Hz < forward whirl", f,
      [{ label: "PSD" + (typeof res.whirl_speed_hz === "number" ? ", whirl " + fmt(res.whirl_speed_hz, 4) + " Hz (" + (res.whirl_speed_hz < 0 ? "backward" : "forward") + ")" : ""), data: s2.psd.filter((_, i) => keep[i]) }],
      { xlabel: "frequency (Hz): backward < 0 < forward", ylabel: contact ? "PSD (m²/Hz)" : "PSD ((m/s²)²/Hz)", logy: true, bands: [[Math.min(0, f[0]), 0]] });
    area.append(note2("Shaded: negative frequencies, backward whirl (in the bit frame); unshaded: forward."));
  } else if (!contact) note(area, "This server's result has no two-sided spectrum (spectrum_two_sided): the sign of the whirl is in whirl_speed_hz and regime.");
  const sp = res.spectrum;
  if (sp && Array.isArray(sp.frequency_hz) && Array.isArray(sp.psd)) {
    const keep = band(sp.frequency_hz, sp.psd, sp.hitting_frequency_hz);
    linePlot(area, "Spectrum: " + (sp.of || "psd"), sp.frequency_hz.filter((_, i) => keep[i]),
      [{ label: "PSD" + (sp.hitting_frequency_hz ? ", hitting at " + fmt(sp.hitting_frequency_hz, 4) + " Hz" : ""), data: sp.psd.filter((_, i) => keep[i]) }],
      { xlabel: "frequency (Hz)", ylabel: contact ? "PSD (m²/Hz)" : "PSD ((m/s²)²/Hz)" });
  }
  const w = res.windows;
  if (Array.isArray(w) && w.length) {
    linePlot(area, "Whirl speed and rotation speed by window", w.map((x) => (x.t_start_s + x.t_end_s) / 2),
      [{ label: "whirl speed (Hz)", data: w.map((x) => x.whirl_speed_hz), points: true }, { label: "rotation speed (Hz)", data: w.map((x) => x.rotation_speed_hz), points: true }],
      { xlabel: "time (s)", ylabel: "speed (Hz)" });
  }
}
const note2 = (text) => { const p = document.createElement("p"); p.className = "muted"; p.textContent = text; return p; };
