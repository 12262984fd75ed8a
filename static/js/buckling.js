// static/js/buckling.js: buckling: the critical loads (with the length of the string at each
// load) against a planned WOB, and each buckling shape on its own depth axis: with
// top_follows_wob each load has its own string length, so no shape shares another's axis.
import { el, fmt } from "./dom.js";
import { toDisp } from "./units.js";
import { linePlot, normShape, forceU, lenU, fDisp } from "./plots.js";

export function renderBuckling(res, area) {
  const loads = res.critical_loads || [];
  const wob = el("input", { type: "text", size: 8, "aria-label": "planned WOB in " + forceU(), value: loads.length ? fmt(fDisp(loads[0].load_n) * 0.5, 3) : "" });
  const t = el("table", { class: "grid", id: "buckling-loads" });
  const hasLen = loads.some((l) => typeof l.top_length_m === "number");
  const fill = () => {
    t.replaceChildren(el("caption", { text: "Critical loads (WOB, compression at the bit) against the planned WOB" }),
      el("thead", {}, el("tr", {}, el("th", { text: "mode" }), el("th", { text: "critical load (" + forceU() + ")" }),
        hasLen ? el("th", { text: "top section length at this load (" + lenU() + ")" }) : null,
        el("th", { text: "string length of the shape (" + lenU() + ")" }), el("th", { text: "planned WOB / critical" }))));
    const w = Number(wob.value);
    for (const l of loads) {
      const ratio = w / fDisp(l.load_n);
      const at = l.shape && l.shape.at_m;
      t.append(el("tr", { class: ratio >= 1 ? "bad" : "" }, el("td", { text: l.index }), el("td", { text: fmt(fDisp(l.load_n), 5) }),
        hasLen ? el("td", { text: typeof l.top_length_m === "number" ? fmt(toDisp(l.top_length_m, "length"), 5) : "" }) : null,
        el("td", { text: at && at.length ? fmt(toDisp(Math.max(...at) - Math.min(...at), "length"), 5) : "" }),
        el("td", { text: isFinite(ratio) ? fmt(ratio, 3) + (ratio >= 1 ? " buckled" : "") : "" })));
    }
  };
  wob.addEventListener("input", fill);
  area.append(el("label", { class: "field" }, el("span", { class: "lbl", text: "planned WOB" }), wob, el("span", { class: "unit", text: forceU() })), t);
  fill();
  const withShape = loads.filter((l) => l.shape && Array.isArray(l.shape.at_m) && l.shape.at_m.length);
  if (!withShape.length) return;
  if (hasLen) area.append(el("p", { class: "muted", text: "The top section follows the WOB (top_follows_wob): each shape is drawn on the length of the string at its own load." }));
  const row = el("div", { class: "plot-row" });
  area.append(row);
  for (const l of withShape)
    linePlot(row, "Shape " + l.index + ": " + fmt(fDisp(l.load_n), 4) + " " + forceU() + ", string " + fmt(toDisp(Math.max(...l.shape.at_m), "length"), 4) + " " + lenU(),
      l.shape.at_m.map((v) => toDisp(v, "length")), [{ label: "mode " + l.index, data: normShape(l.shape.value) }],
      { xlabel: "depth along the string (" + lenU() + ")", ylabel: "lateral displacement (normalised)", depth: true, width: 300, height: 460 });
}
