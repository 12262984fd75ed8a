// static/js/buckling.js: buckling: critical loads against a planned WOB, the shapes.
import { el, fmt, niceStep } from "./dom.js";
import { dispUnit, toDisp, factorOf, unitSystem } from "./units.js";
import { linePlot, orbitPlot, plotBox, pngButton, kvTable, scalarsOf, nestedTables, normShape, renderGeneric, COLORS, forceU, lenU, fDisp } from "./plots.js";

export function renderBuckling(res, area) {
  const loads = res.critical_loads || [];
  const wob = el("input", { type: "text", size: 8, "aria-label": "planned WOB in " + forceU(), value: loads.length ? fmt(fDisp(loads[0].load_n) * 0.5, 3) : "" });
  const t = el("table", { class: "grid" });
  const fill = () => {
    t.replaceChildren(el("caption", { text: "Critical loads against the planned WOB" }),
      el("thead", {}, el("tr", {}, el("th", { text: "mode" }), el("th", { text: "critical load (" + forceU() + ")" }), el("th", { text: "WOB / critical" }))));
    const w = Number(wob.value);
    for (const l of loads) {
      const ratio = w / fDisp(l.load_n);
      t.append(el("tr", { class: ratio >= 1 ? "bad" : "" }, el("td", { text: l.index }), el("td", { text: fmt(fDisp(l.load_n), 5) }),
        el("td", { text: isFinite(ratio) ? fmt(ratio, 3) + (ratio >= 1 ? " buckled" : "") : "" })));
    }
  };
  wob.addEventListener("input", fill);
  area.append(el("label", { class: "field" }, el("span", { class: "lbl", text: "planned WOB" }), wob, el("span", { class: "unit", text: forceU() })), t);
  fill();
  const withShape = loads.filter((l) => l.shape && l.shape.at_m);
  if (withShape.length)
    linePlot(area, "Buckling shapes along depth", withShape[0].shape.at_m.map((v) => toDisp(v, "length")),
      withShape.map((l) => ({ label: "load " + l.index + " (" + fmt(fDisp(l.load_n), 4) + " " + forceU() + ")", data: normShape(l.shape.value) })),
      { xlabel: "depth (" + lenU() + ")", ylabel: "normalised shape", depth: true });
  if (loads.length)
    linePlot(area, "Critical loads", loads.map((l) => l.index), [{ label: "critical load (" + forceU() + ")", data: loads.map((l) => fDisp(l.load_n)), points: true }],
      { xlabel: "mode", ylabel: forceU() });
}
