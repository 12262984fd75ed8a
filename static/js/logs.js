// static/js/logs.js: logs: upload with progress, column preview, the mapping of columns to
// the channels of identify.surface and identify.whirl (accelerometers or contact sensors).
import { $, el, fmt, clearAllErrors, showFieldError } from "./dom.js";
import { apiKey, errorText } from "./api.js";
import { dispUnit, parseQuantity, qString, isUnit } from "./units.js";
import { buildParamsForm, paramsState, kindByName, resetParamFields, addSchemaFields } from "./params.js";
import { showView } from "./views.js";
let lastUpload = null;
export function uploadLog(file) {
  const prog = $("upload-progress"), st = $("upload-status");
  prog.hidden = false; prog.value = 0;
  st.className = ""; st.textContent = "uploading " + file.name + "…";
  // the previous log's mapping is gone until this one is previewed (data-upload marks that)
  delete st.dataset.upload;
  $("log-mapping").replaceChildren();
  const head = file.slice(0, 65536).text();
  const xhr = new XMLHttpRequest();
  xhr.open("POST", "/api/v1/uploads");
  if (apiKey()) xhr.setRequestHeader("Authorization", "Bearer " + apiKey());
  xhr.setRequestHeader("Content-Type", /\.las$/i.test(file.name) ? "text/plain" : "text/csv");
  xhr.upload.onprogress = (e) => { if (e.lengthComputable) prog.value = e.loaded / e.total; };
  xhr.onload = async () => {
    let body = null;
    try { body = JSON.parse(xhr.responseText); } catch (e) { /* not JSON */ }
    if (xhr.status !== 201 && xhr.status !== 200) { st.className = "error"; st.textContent = "upload failed: " + errorText({ status: xhr.status, body }); return; }
    prog.value = 1;
    lastUpload = body;
    st.className = "status-succeeded";
    st.textContent = "uploaded " + file.name + ": " + body.format + ", " + body.rows + " rows, id " + body.id;
    previewLog(body, await head);
    renderMapping();
    st.dataset.upload = body.id;
  };
  xhr.onerror = () => { st.className = "error"; st.textContent = "upload failed: network error"; };
  xhr.send(file);
}
export function previewLog(up, text) {
  const box = $("log-preview");
  box.replaceChildren();
  const names = (up.columns || []).map((c) => (typeof c === "string" ? c : c.name));
  const units = (up.columns || []).map((c) => (typeof c === "object" && c.unit ? c.unit : ""));
  let rows = [];
  if (up.format === "csv") {
    rows = text.split(/\r?\n/).filter((l) => l.trim() && !l.startsWith("#")).slice(1, 9).map((l) => l.split(","));
  } else {
    const a = text.split(/\r?\n/); const i = a.findIndex((l) => /^~A/i.test(l));
    if (i >= 0) rows = a.slice(i + 1, i + 9).filter((l) => l.trim()).map((l) => l.trim().split(/\s+/));
  }
  const t = el("table", { class: "grid", id: "log-columns" }, el("caption", { text: "Columns of the log (first rows)" }));
  t.append(el("thead", {}, el("tr", {}, ...names.map((n, i) => el("th", { scope: "col", text: n + (units[i] ? " (" + units[i] + ")" : "") })))));
  const tb = el("tbody");
  for (const r of rows) tb.append(el("tr", {}, ...names.map((n, i) => el("td", { text: r[i] === undefined ? "" : r[i].trim() }))));
  t.append(tb);
  box.append(t);
}
export const ROLES = {
  "identify.surface": ["time", "force", "displacement", "acceleration"],
  "identify.whirl": ["time", "ax1", "ax2", "ay"],
};
export function renderMapping() {
  const box = $("log-mapping");
  box.replaceChildren();
  if (!lastUpload) return;
  const names = (lastUpload.columns || []).map((c) => (typeof c === "string" ? c : c.name));
  const kindSel = el("select", { id: "map-kind", "aria-label": "identification kind" });
  for (const k of Object.keys(ROLES)) kindSel.append(el("option", { value: k, text: k }));
  const fs = el("fieldset", {}, el("legend", { text: "Map columns to channels" }), el("label", { class: "field" }, el("span", { class: "lbl", text: "kind" }), kindSel));
  const methodSel = el("select", { id: "map-method", "aria-label": "identification method" },
    el("option", { value: "accelerometers", text: "accelerometers" }), el("option", { value: "contact_sensors", text: "contact sensors" }));
  const methodBox = el("label", { class: "field" }, el("span", { class: "lbl", text: "method" }), methodSel);
  fs.append(methodBox);
  const roles = el("div");
  fs.append(roles);
  const contact = () => kindSel.value === "identify.whirl" && methodSel.value === "contact_sensors";
  const fillRoles = () => {
    roles.replaceChildren();
    methodBox.hidden = kindSel.value !== "identify.whirl";
    for (const role of contact() ? ["time"] : ROLES[kindSel.value]) {
      const s = el("select", { id: "map-" + role, "aria-label": "column for " + role });
      s.append(el("option", { value: "", text: "—" }));
      const guess = names.find((n) => n.toLowerCase() === role) || names.find((n) => n.toLowerCase().startsWith(role.slice(0, 3))) || "";
      for (const n of names) s.append(el("option", { value: n, text: n, selected: n === guess }));
      roles.append(el("label", { class: "field" }, el("span", { class: "lbl", text: role }), s));
    }
    if (contact()) fillContact(roles, names);
  };
  kindSel.addEventListener("change", fillRoles);
  methodSel.addEventListener("change", fillRoles);
  fillRoles();
  fs.append(el("button", { type: "button", id: "map-apply", text: "Use in the analysis form", onclick: () => {
    const kind = kindSel.value;
    let cs = null;
    if (contact()) { cs = readContact(); if (!cs) return; }
    $("kind").value = kind;
    buildParamsForm(kind);
    paramsState.upload = lastUpload.id;
    const ch = { ...(paramsState.channels || {}) };
    if (cs) {
      // the example is of the accelerometer method: drop its roles and radius
      for (const r of ["ax1", "ax2", "ay", "units"]) delete ch[r];
      delete paramsState.accelerometer_radius;
      paramsState.method = "contact_sensors";
      ch.sensors = cs.sensors;
      paramsState.bit_radius = cs.bit_radius;
      if (cs.rotation_speed) paramsState.rotation_speed = cs.rotation_speed; else delete paramsState.rotation_speed;
      if (cs.calibration) paramsState.calibration = cs.calibration; else delete paramsState.calibration;
    } else if (kind === "identify.whirl") { paramsState.method = "accelerometers"; delete ch.sensors; }
    for (const role of contact() ? ["time"] : ROLES[kind]) { const v = $("map-" + role).value; if (v) ch[role] = v; else delete ch[role]; }
    // units the example assumed for columns that are not mapped make no sense: keep only mapped roles
    if (ch.units) for (const r of Object.keys(ch.units)) if (!ch[r]) delete ch.units[r];
    if (ch.units && Object.keys(ch.units).length === 0) delete ch.units;
    paramsState.channels = ch;
    const form = $("params-form"); form.replaceChildren();
    resetParamFields();
    const fs2 = el("fieldset", {}, el("legend", { text: "Parameters of " + kind }));
    addSchemaFields(fs2, kindByName(kind).params_schema || {}, paramsState, "params");
    form.append(fs2);
    showView("analysis");
  } }));
  box.append(fs);
}

// Contact sensors of identify.whirl (DESIGN 5.5, eq. 7.23): any number >= 3 of columns with
// their angles in the bit frame, the bit radius and an optional calibration table (sensor
// output against gauge-to-wall distance) when the columns are raw outputs.
export function fillContact(box, names) {
  const tsel = box.querySelector("#map-time");
  const timeCol = (tsel && tsel.value) || "";
  const guess = names.filter((n) => n !== timeCol);
  const list = el("div", { id: "map-sensors" });
  const addRow = (col, angle) => {
    const i = list.children.length;
    const s = el("select", { class: "map-sensor", "aria-label": "column of sensor " + (i + 1) });
    s.append(el("option", { value: "", text: "—" }));
    for (const n of names) s.append(el("option", { value: n, text: n, selected: n === col }));
    const a = el("input", { type: "text", class: "map-angle", size: 7, inputmode: "decimal", value: angle === undefined ? "" : fmt(angle, 6),
      "aria-label": "angle of sensor " + (i + 1) });
    const row = el("div", { class: "field sensor-row" }, el("span", { class: "lbl", text: "sensor " + (i + 1) }), s,
      el("span", { class: "lbl", text: " angle" }), a, el("span", { class: "unit", text: "deg" }),
      el("button", { type: "button", class: "small secondary", text: "×", "aria-label": "remove sensor " + (i + 1), onclick: () => row.remove() }));
    list.append(row);
  };
  guess.forEach((n, i) => addRow(n, (360 * i) / guess.length));
  while (list.children.length < 3) addRow("", undefined);
  const small = "p_small";
  const inp = (id, label, q, hint) => el("label", { class: "field" }, el("span", { class: "lbl", text: label }),
    el("input", { type: "text", id, size: 12, "aria-label": label }), q ? el("span", { class: "unit", "data-q": q, text: dispUnit(q) }) : null,
    hint ? el("span", { class: "hint", text: hint }) : null);
  box.append(el("p", { class: "hint", text: "Contact sensors (at least 3): column and angle in the bit frame; the guess spaces them evenly." }), list,
    el("div", {}, el("button", { type: "button", id: "map-add-sensor", class: "secondary small", text: "Add sensor", onclick: () => addRow("", undefined) })),
    inp("map-bit-radius", "bit_radius *", small), inp("map-rotation-speed", "rotation_speed", "p_rpm", "optional"),
    inp("map-cal-output", "calibration output", null, "optional: sensor outputs, comma separated, strictly monotonic"),
    inp("map-cal-distance", "calibration distance", small, "the gauge-to-wall distances of those outputs"));
}
// The contact-sensor mapping as params pieces, or null with the faulty field marked.
export function readContact() {
  clearAllErrors();
  const sensors = [];
  for (const row of document.querySelectorAll("#map-sensors .sensor-row")) {
    const col = row.querySelector(".map-sensor").value, a = row.querySelector(".map-angle");
    if (!col && !a.value.trim()) continue;
    if (!col) { showFieldError(a, "choose the sensor's column"); return null; }
    const r = parseQuantity(a.value, "p_angle");
    if (r.error || r.si === null) { showFieldError(a, r.error || "an angle is needed"); return null; }
    sensors.push({ column: col, angle: qString(r.si, "p_angle") });
  }
  if (sensors.length < 3) { showFieldError($("map-add-sensor"), "at least 3 sensors are needed"); return null; }
  const quantity = (id, q, required) => {
    const i = $(id), r = parseQuantity(i.value, q);
    if (r.error) { showFieldError(i, r.error); return undefined; }
    if (r.si === null) { if (required) showFieldError(i, "required"); return required ? undefined : null; }
    return qString(r.si, q);
  };
  const bit_radius = quantity("map-bit-radius", "p_small", true);
  if (bit_radius === undefined) return null;
  const rotation_speed = quantity("map-rotation-speed", "p_rpm", false);
  if (rotation_speed === undefined) return null;
  let calibration = null;
  const co = $("map-cal-output"), cd = $("map-cal-distance");
  const list = (t) => t.split(/[,;\s]+/).filter((x) => x !== "");
  if (co.value.trim() || cd.value.trim()) {
    const out = list(co.value).map(Number);
    if (out.length < 2 || out.some((x) => !isFinite(x))) { showFieldError(co, "at least 2 numbers are needed"); return null; }
    // distances: numbers in the shown unit, or one unit after the list ("0, 4, 8 mm")
    let txt = cd.value.trim(), unit = null;
    const m = /^(.*?)\s*([A-Za-z][\w*/]*)$/.exec(txt);
    if (m && isUnit(m[2])) { txt = m[1]; unit = m[2]; }
    const ds = list(txt).map((x) => parseQuantity(x + (unit ? " " + unit : ""), "p_small"));
    if (ds.length !== out.length || ds.some((r) => r.error || r.si === null)) { showFieldError(cd, "one distance per output is needed"); return null; }
    calibration = { output: out, distance: ds.map((r) => qString(r.si, "p_small")) };
  }
  return { sensors, bit_radius, rotation_speed, calibration };
}


// The log file chooser; the mapping's bare numbers follow the unit switch (unitsChanged).
export function initLogs() {
  $("log-file").addEventListener("change", (e) => { const f = e.target.files[0]; e.target.value = ""; if (f) uploadLog(f); });
}
export function unitsChanged() {
  for (const u of document.querySelectorAll("#log-mapping .unit[data-q]")) u.textContent = dispUnit(u.dataset.q);
}
