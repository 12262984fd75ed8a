// static/js/modal.js: modal.axial, modal.torsional, modal.lateral: the natural
// frequencies (3 decimals, as the thesis tables) and the mode shapes along depth.
import { el, fmt, niceStep } from "./dom.js";
import { dispUnit, toDisp, factorOf, unitSystem } from "./units.js";
import { linePlot, orbitPlot, plotBox, pngButton, kvTable, scalarsOf, nestedTables, normShape, renderGeneric, COLORS, forceU, lenU, fDisp } from "./plots.js";

export function renderModes(res, area, h) {
  const modes = res.modes || [];
  const tors = h.job.kind === "modal.torsional";
  const t = el("table", { class: "grid modes", id: "modes-table" });
  t.append(el("caption", { text: "Natural frequencies" }));
  // modal mass and stiffness in the chosen system: kg / lbm, N/m / lbf/in (torsional:
  // kg*m2 / lbm*ft2, N*m/rad / lbf*ft/rad)
  const qm = tors ? "inertia" : "mass", qk = tors ? "rot_stiffness" : "stiffness";
  const dirs = modes.some((m) => m.whirl);
  t.append(el("thead", {}, el("tr", {}, el("th", { text: "mode" }), el("th", { text: "frequency (Hz)" }), el("th", { text: "rpm" }),
    dirs ? el("th", { text: "whirl" }) : null,
    el("th", { text: (tors ? "modal inertia (" : "modal mass (") + dispUnit(qm) + ")" }), el("th", { text: "modal stiffness (" + dispUnit(qk) + ")" }))));
  const tb = el("tbody");
  for (const m of modes) tb.append(el("tr", {}, el("td", { text: m.index }), el("td", { class: "freq", text: m.frequency_hz.toFixed(3) }),
    el("td", { text: fmt(60 * m.frequency_hz, 5) }), dirs ? el("td", { text: m.whirl || "" }) : null,
    el("td", { class: "modal-mass", text: fmt(toDisp(m.modal_mass, qm), 5) }), el("td", { text: fmt(toDisp(m.modal_stiffness, qk), 5) })));
  t.append(tb);
  area.append(t);
  const withShape = modes.filter((m) => m.shape && m.shape.at_m);
  if (withShape.length) {
    const x = withShape[0].shape.at_m.map((v) => toDisp(v, "length"));
    linePlot(area, "Mode shapes along depth", x, withShape.slice(0, 8).map((m) => ({ label: "mode " + m.index + " (" + m.frequency_hz.toFixed(2) + " Hz)",
      data: normShape(m.shape.value) })), { xlabel: "depth along the string (" + lenU() + ")", ylabel: (tors ? "twist" : h.job.kind === "modal.axial" ? "axial displacement" : "lateral displacement") + " (normalised)", depth: true });
  }
}
