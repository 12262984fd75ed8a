// tests/browser/test_results16.mjs: issue 16's dashboard in Debian's headless Chromium against
// the real server: every kind's result (each plot has data and axis titles with units, all
// in oilfield units; a screenshot each), plots that cannot mislead (each buckling shape on its
// own length, forward/backward in Campbell's legend, hole and clearance circles on orbits,
// contact force, warnings first, identify.whirl's bit frame and two-sided spectrum, the
// result area cleared when the kind changes), the critical-speed map, batches with the
// stick-slip severity map, the printable report (print media and page.pdf) and the history's
// model and headline. Fields of the issue 16 result contract (docs/API-results.md of the API
// half) that a server may not send yet are checked on results built here to that contract
// (window.drilldynRender draws a result object with its kind's renderer).
import { writeFileSync, mkdirSync } from "node:fs";
import path from "node:path";
import { check, fail, tally, session, shots } from "./harness.mjs";

const s = session("drilldyn-web16-");
const close = (a, b, rel) => Math.abs(a - b) <= rel * Math.abs(b);
// SI-only units in an axis title (in oilfield none may show): m, mm, kN, N, kg, N*m ...
const SI_ONLY = /\((?:[^)]*\b(?:mm|kN|kg|N\*m|N\/m|m\/N|mm\/N|N)\b[^)]*|m|m²\/Hz)\)/;

async function put(page, dataPath, value) {
  const loc = page.locator(`[data-path="${dataPath}"]`);
  await loc.fill(String(value));
  await loc.dispatchEvent("change");
}
const shot = (page, name) => page.screenshot({ path: path.join(shots, name + ".png"), fullPage: true });
async function waitStatus(page, statuses, ms) {
  await page.waitForFunction((st) => st.includes(document.getElementById("run-status").dataset.status), statuses, { timeout: ms });
}
// Every plot under `sel`: caption, axis titles, data count and saturated pixels of its canvas
// (the series are saturated colours; axes, grid and text grey).
function figures(page, sel) {
  return page.$$eval(sel + " figure.plot", (figs) => figs.map((f) => {
    const c = f.querySelector("canvas");
    let px = -1;
    if (c) {
      const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
      px = 0;
      for (let k = 0; k < d.length; k += 4) if (d[k + 3] > 128 && Math.max(d[k], d[k + 1], d[k + 2]) - Math.min(d[k], d[k + 1], d[k + 2]) > 60) px++;
    }
    const cap = f.querySelector("figcaption");
    return { title: cap ? cap.firstChild.textContent : "", x: f.dataset.xlabel || "", y: f.dataset.ylabel || "", n: Number(f.dataset.points || 0), px,
      xmax: Number(f.dataset.xmax), circles: f.dataset.circles || "", legend: (f.querySelector(".u-legend") || { textContent: "" }).textContent };
  }));
}
// The checks every plot passes: data drawn, both axes titled with a unit in parentheses, and
// in oilfield no SI-only unit.
function plotsOk(kind, figs, oilfield) {
  check(figs.length > 0, kind + ": at least one plot", figs.length);
  const bad = figs.filter((f) => !(f.n > 0 && f.px > 30 && /\(.+\)/.test(f.x) && /\(.+\)/.test(f.y)));
  check(!bad.length, kind + ": every plot has data and axis titles with units", JSON.stringify(bad.map((f) => [f.title, f.x, f.y, f.n, f.px])));
  if (oilfield) {
    const si = figs.filter((f) => SI_ONLY.test(f.x) || SI_ONLY.test(f.y));
    check(!si.length, kind + ": no SI-only unit on an oilfield axis", JSON.stringify(si.map((f) => [f.title, f.x, f.y])));
  }
}

// The modal.axial table in oilfield: modal mass and stiffness in lbm and lbf/in, the same
// values as the result's SI numbers (1 lbm = 0.45359237 kg, 1 lbf/in = 4.4482216152605/0.0254
// N/m exactly; 5 digits shown: 1e-4).
async function oilfieldModes(page, base, status) {
  try {
    const id = (/ (j[0-9a-f]+):/.exec(status) || [])[1];
    const res = await (await page.request.get(base + "/api/v1/jobs/" + id + "/result")).json();
    const head = await page.textContent("#modes-table thead");
    const cells = await page.$$eval("#modes-table tbody tr:first-child td", (t) => t.map((x) => Number(x.textContent)));
    const m0 = res.modes[0];
    check(/modal mass \(lbm\)/.test(head) && /modal stiffness \(lbf\/in\)/.test(head) && close(cells[3] * 0.45359237, m0.modal_mass, 1e-4) &&
      close(cells[4] * 4.4482216152605 / 0.0254, m0.modal_stiffness, 1e-4), "modal.axial: modal mass and stiffness in oilfield units", head + " " + cells.join(","));
  } catch (e) { fail("modal.axial oilfield table", e); }
}
// The whirl.fem example at 0.4 s: a 5 mm orbit in a 1 mm clearance, said prominently (the
// result's contact_too_soft warning, or the page's note on a server without it); the contact
// force plotted, or its absence said.
async function beyondClearance(page) {
  try {
    const warn = await page.evaluate(() => ({ box: [...document.querySelectorAll("#result-area .warnings li")].map((l) => l.dataset.code),
      note: [...document.querySelectorAll("#result-area p.note")].map((p) => p.textContent).join(" ") }));
    check(warn.box.includes("contact_too_soft") || /into the wall/.test(warn.note), "whirl.fem orbit beyond the clearance is flagged", JSON.stringify(warn));
    const contact = await page.evaluate(() => !![...document.querySelectorAll("#result-area figure.plot figcaption")].find((c) => /contact force/i.test(c.textContent)) ||
      /contact_force_n/.test(document.getElementById("result-area").textContent));
    check(contact, "whirl.fem: contact force plotted, or its absence from the result said");
  } catch (e) { fail("whirl.fem warning", e); }
}

async function main() {
  mkdirSync(shots, { recursive: true });
  let base, page;
  try { base = await s.startServer(); page = await s.browser(); check(true, "server and headless chromium start"); } catch (e) { fail("server and headless chromium start", e); return; }
  const errors = [];
  page.on("pageerror", (e) => errors.push(e.message));
  page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
  page.on("response", (r) => { if (r.status() >= 400) errors.push(r.status() + " " + r.url().replace(base, "")); });
  page.setDefaultTimeout(15000);
  console.log("# browser up at " + ((Date.now() - t0) / 1000).toFixed(1) + " s");
  await page.goto(base + "/", { waitUntil: "load" });
  await page.waitForFunction(() => document.querySelectorAll("#kind option").length >= 13);
  const kinds = await page.$$eval("#kind option", (o) => o.map((x) => x.value));

  // 1. every kind that needs no upload, from its example, in oilfield units
  await page.selectOption("#units", "oilfield");
  await page.click("#tab-analysis");
  let prevShown = false;
  const results = {};
  for (const kind of kinds.filter((k) => !k.startsWith("identify."))) {
    try {
      await page.selectOption("#kind", kind);
      await page.dispatchEvent("#kind", "change");
      if (prevShown) check(await page.$$eval("#result-area *", (e) => e.length) === 0, kind + ": the previous kind's result is cleared when the kind changes");
      if (await page.isVisible("#kind-example-model")) await page.click("#kind-example-model");
      await page.click("#tab-analysis");
      if (kind === "whirl.fem") await put(page, "params.duration", "0.4");   // s: 2000 samples, the 4 s example takes minutes
      await page.fill("#job-label", "issue16 " + kind);
      await page.click("#run");
      await waitStatus(page, ["succeeded", "failed", "rejected"], 40000);
      const st = await page.textContent("#run-status");
      if (!check(/succeeded/.test(st), kind + " example runs", st)) continue;
      await page.waitForSelector("#result-area figure.plot", { timeout: 10000 });
      await page.waitForTimeout(50);
      const figs = await figures(page, "#result-area");
      results[kind] = figs;
      plotsOk(kind, figs, true);
      // every table heading and row name in oilfield units too
      const heads = await page.$$eval("#result-area th, #result-area caption", (t) => t.map((x) => x.textContent));
      const siHeads = heads.filter((h) => SI_ONLY.test(h));
      check(!siHeads.length, kind + ": no SI-only unit in a table", siHeads.join(" | "));
      if (kind === "modal.axial") await oilfieldModes(page, base, st);
      if (kind === "whirl.fem") await beyondClearance(page);
      await shot(page, "16-" + kind.replace(/\./g, "-"));
      prevShown = true;
      console.log("# " + kind + " shown at " + ((Date.now() - t0) / 1000).toFixed(1) + " s");
    } catch (e) { fail(kind + " result drawn", e); }
  }

  console.log("# " + ((Date.now() - t0) / 1000).toFixed(1) + " s");
  // 1b. what each plot says
  try {
    const b = results.buckling || [];
    const shapes = b.filter((f) => /^Shape \d/.test(f.title));
    check(shapes.length >= 2 && !b.some((f) => /Critical loads$/.test(f.title)), "buckling: one plot per shape, no bare 'critical loads' chart", b.map((f) => f.title).join(" | "));
    // with top_follows_wob the strings differ in length: each shape's axis ends at its own length
    const ends = shapes.map((f) => f.xmax);
    check(ends.length >= 2 && new Set(ends.map((v) => v.toPrecision(4))).size === ends.length && ends.slice(1).some((v) => v > ends[0] * 1.1),
      "buckling: each shape on its own length axis (ends " + ends.map((v) => v.toFixed(0)).join(", ") + " ft)", ends.join(","));
    const c = (results["campbell.lateral"] || [])[0] || { legend: "" };
    check(/forward/.test(c.legend) && /backward/.test(c.legend), "Campbell legend names forward and backward whirl", c.legend.slice(0, 200));
    for (const k of ["whirl.lumped", "whirl.fem"]) {
      const w = results[k] || [];
      check(w.some((f) => /clearance/.test(f.circles)) && w.some((f) => /hole/.test(f.circles)), k + ": clearance circle on the orbit and the hole to scale", w.map((f) => f.title + "[" + f.circles + "]").join(" | "));
    }
    const rt = (results["response.time"] || [])[0] || { y: "" };
    check(!/SI/.test(rt.y) && /displacement \(in\)/.test(rt.y), "response.time axis names its quantity and unit, not 'value (SI)'", rt.y);
  } catch (e) { fail("plots that cannot mislead", e); }

  console.log("# " + ((Date.now() - t0) / 1000).toFixed(1) + " s");
  // 3. results to the issue 16 contract (docs/API-results.md) drawn with their renderers, in SI
  try {
    await page.selectOption("#units", "si");
    const rpm = Array.from({ length: 31 }, (_, i) => 10 * i);
    const wobRow = (w, f1) => ({ wob_n: w, buckled: false,
      curves: [{ mode: 1, whirl: "backward", rpm, frequency_hz: rpm.map((r) => f1 - r / 600) }, { mode: 1, whirl: "forward", rpm, frequency_hz: rpm.map((r) => f1 + r / 600) }],
      critical_speeds: [{ mode: 1, whirl: "forward", order: 1, rpm: 60 * f1 / 0.9, frequency_hz: f1 / 0.9 * 1, band_rpm: [54 * f1 / 0.9, 66 * f1 / 0.9] }],
      avoid_bands: [{ from_rpm: 54 * f1 / 0.9, to_rpm: 66 * f1 / 0.9, critical_speeds: [0] }], safe_windows: [{ from_rpm: 0, to_rpm: 54 * f1 / 0.9 }, { from_rpm: 66 * f1 / 0.9, to_rpm: 300 }],
      first_critical_rpm: 60 * f1 / 0.9 });
    const cs = { rpm_from: 0, rpm_to: 300, margin: 0.1, orders: [1], axial_load: "distributed",
      wobs: [wobRow(0, 2.4), wobRow(50000, 1.8), { wob_n: 100000, buckled: true, curves: [], critical_speeds: [], avoid_bands: [{ from_rpm: 0, to_rpm: 300, critical_speeds: [] }], safe_windows: [] }],
      safe_at_all_wobs: [], first_critical_rpm: 120, safe_windows: 0, widest_safe_window_rpm: 0 };
    await page.evaluate((r) => window.drilldynRender("critical_speeds", r), cs);
    const figs = await figures(page, "#result-area");
    plotsOk("critical_speeds (contract)", figs, false);
    check(figs[0] && /WOB x rpm/.test(figs[0].title) && figs[0].n >= 3, "critical_speeds: WOB x rpm chart with its critical speeds", JSON.stringify(figs[0]));
    // 50 kN: the band of the 120 rpm crossing is 108-132 rpm
    await page.fill("#op-wob", "50"); await page.fill("#op-rpm", "125"); await page.dispatchEvent("#op-rpm", "change");
    const inside = await page.$eval("#op-verdict", (v) => [v.dataset.ok, v.textContent]);
    await page.fill("#op-rpm", "200"); await page.dispatchEvent("#op-rpm", "change");
    const outside = await page.$eval("#op-verdict", (v) => [v.dataset.ok, v.textContent]);
    await page.fill("#op-wob", "100"); await page.dispatchEvent("#op-wob", "change");
    const buckled = await page.$eval("#op-verdict", (v) => [v.dataset.ok, v.textContent]);
    check(inside[0] === "false" && outside[0] === "true" && buckled[0] === "false" && /buckled/.test(buckled[1]),
      "critical_speeds: the operating point is judged against the avoid bands (125 rpm avoid, 200 rpm safe, 100 kN buckled)", JSON.stringify([inside, outside, buckled]));
    await shot(page, "16-critical-speeds-contract");
    // campbell.lateral carrying the server's critical speeds (contract section 2): drawn as given
    const w0 = cs.wobs[0];
    await page.evaluate((r) => window.drilldynRender("campbell.lateral", r), { sweep: "rpm", curves: w0.curves.map((c, i) => ({ ...c, mode: i + 1 })), orders: [1], margin: 0.1,
      critical_speeds: w0.critical_speeds, avoid_bands: w0.avoid_bands, safe_windows: w0.safe_windows, first_critical_rpm: w0.first_critical_rpm });
    const cb = await figures(page, "#result-area");
    const safe = await page.textContent("#result-area .safe-list");
    check(/from the server/.test(cb[0].title) && /backward/.test(cb[0].legend) && /^Safe rpm: 0–144, 176–300\. Critical: 160 \(mode 1 forward, 1×\)/.test(safe),
      "campbell.lateral: the server's critical speeds and bands drawn as given", cb[0].title + " / " + safe);

    // today's campbell.lateral (no server critical speeds): the excitation presets set the orders
    await page.evaluate((r) => window.drilldynRender("campbell.lateral", r), { sweep: "rpm", curves: w0.curves.map((c, i) => ({ ...c, mode: i + 1 })) });
    await page.selectOption('#result-area select[aria-label="excitation preset"]', "1, 5");
    const leg = await page.textContent("#result-area figure.plot .u-legend");
    const crit5 = await page.textContent("#result-area .safe-list");
    check(/5× rpm/.test(leg) && /5×\)/.test(crit5), "Campbell: the 5-blade bit preset adds the 5× line and its crossings", leg + " / " + crit5);

    // whirl.lumped with the contract's fields: warnings first, clearance, contact force
    const n = 400, t = Array.from({ length: n }, (_, i) => i * 0.01);
    const wl = { closed_form: { whirl_speed_hz: -6.6 }, warnings: [{ code: "contact_too_soft", message: "the bit goes 18 % of the clearance into the wall" }],
      simulation: { regime: "backward", whirl_radius_m: 0.0059, time_s: t, x_m: t.map((v) => 0.0059 * Math.cos(-6.6 * 2 * Math.PI * v)), y_m: t.map((v) => 0.0059 * Math.sin(-6.6 * 2 * Math.PI * v)),
        clearance_m: 0.005, hole_radius_m: 0.105, contact_force_n: t.map(() => 9000), max_penetration_m: 0.0009, samples_per_whirl_cycle: 15 } };
    await page.evaluate((r) => window.drilldynRender("whirl.lumped", r), wl);
    const first = await page.$eval("#result-area .render-test > *", (e) => e.className);
    // the result's warning is not repeated by the page's own note
    const dupNote = await page.$$eval("#result-area p.note", (p) => p.some((x) => /into the wall/.test(x.textContent)));
    check(!dupNote, "whirl result: the server's contact_too_soft warning is not repeated by a page note");
    const wf = await figures(page, "#result-area");
    plotsOk("whirl.lumped (contract)", wf, false);
    const cf = wf.find((f) => /contact force/.test(f.title));
    check(first === "warnings" && !!cf && cf.n === n, "whirl result: warnings shown first, contact force against time plotted", first + " " + JSON.stringify(cf));
    check(wf.some((f) => /clearance/.test(f.circles)) && wf.some((f) => /hole/.test(f.circles)), "whirl result: clearance_m and hole_radius_m circles drawn");
    await shot(page, "16-whirl-lumped-contract");

    // identify.whirl with accelerometers: bit-frame vector, pseudo-trajectory, two-sided spectrum
    const W = 2 * Math.PI * 3, ts = Array.from({ length: 256 }, (_, i) => i / 128);
    const fr = Array.from({ length: 129 }, (_, i) => (i - 64) * 0.5);
    const iw = { method: "accelerometers", regime: "backward", whirl_speed_hz: -9.5, whirl_radius_m: 0.004, rotation_speed_hz: 2,
      bit_frame: { time_s: ts, x_m_s2: ts.map((v) => 3 * Math.cos(-W * v)), y_m_s2: ts.map((v) => 3 * Math.sin(-W * v)) },
      orbit: { x_m: ts.map((v) => 0.004 * Math.cos(W * v)), y_m: ts.map((v) => 0.004 * Math.sin(W * v)), of: "pseudo-trajectory" },
      spectrum_two_sided: { of: "a_x + i a_y, bit frame", frequency_hz: fr, psd: fr.map((f) => 1e-4 + Math.exp(-((f + 11.5) ** 2))) }, warnings: [] };
    await page.evaluate((r) => window.drilldynRender("identify.whirl", r), iw);
    const idf = await figures(page, "#result-area");
    plotsOk("identify.whirl accelerometers (contract)", idf, false);
    const two = idf.find((f) => /Two-sided/.test(f.title));
    check(idf.some((f) => /bit frame/.test(f.title) && /acceleration/.test(f.title)) && idf.some((f) => /pseudo-trajectory/.test(f.title)) &&
      !!two && /backward/.test(two.x) && /forward/.test(two.x), "identify.whirl: bit-frame vector, orbit and two-sided spectrum with forward/backward", idf.map((f) => f.title + " [" + f.x + "]").join(" | "));
    await shot(page, "16-identify-whirl-contract");
    // today's identify.whirl result (bit_acceleration, no two-sided spectrum): notes, no error
    await page.evaluate((r) => window.drilldynRender("identify.whirl", r), { method: "accelerometers", regime: "forward", whirl_speed_hz: 2,
      bit_acceleration: { time_s: ts, a_xb_m_s2: ts.map((v) => Math.cos(W * v)), a_yb_m_s2: ts.map((v) => Math.sin(W * v)) }, time_average: null });
    const older = await page.evaluate(() => ({ figs: document.querySelectorAll("#result-area figure.plot").length, notes: document.querySelectorAll("#result-area p.note").length,
      err: document.querySelectorAll("#result-area .error").length }));
    check(older.figs >= 1 && older.notes >= 1 && older.err === 0, "identify.whirl without the new fields: drawn with a note, no error", JSON.stringify(older));
  } catch (e) { fail("results to the issue 16 contract", e); }

  console.log("# " + ((Date.now() - t0) / 1000).toFixed(1) + " s");
  // 4. a batch: an rpm x WOB sweep of torsional.stick_slip, its progress, summary and severity map
  try {
    await page.selectOption("#units", "oilfield");
    await page.selectOption("#kind", "torsional.stick_slip");
    await page.dispatchEvent("#kind", "change");
    await page.click("#kind-example-model");
    await page.click("#tab-batches");
    const rows = ["params.top_drive.rpm,params.bit.wob,params.bit.mode,params.bit.bit_radius,params.bit.mu_static,params.bit.mu_dynamic,params.bit.decay_speed"];
    for (const r of [40, 100, 200]) for (const w of [20, 60, 120]) rows.push(`${r} rpm,${w} kN,on_bottom,4.25 in,0.8,0.5,10 rpm`);
    await page.fill("#batch-sweep", rows.join("\n"));
    await page.fill("#batch-label", "stick-slip map");
    await page.click("#batch-submit");
    await page.waitForFunction(() => document.getElementById("batch-detail").dataset.status === "succeeded", null, { timeout: 40000 });
    const sum = await page.$$eval("#batch-summary tbody tr", (r) => r.length);
    const head = await page.textContent("#batch-summary thead");
    check(sum === 9 && /stick_slip_severity/.test(head) && /params\.top_drive\.rpm/.test(head), "batch summary table: 9 cases with their inputs and headlines", sum + " " + head);
    const map = await figures(page, "#batch-map");
    check(map.length === 1 && map[0].n === 9 && /rpm/.test(map[0].x) && /WOB \(klbf\)/.test(map[0].y) && map[0].px > 1000, "stick-slip severity map over rpm x WOB (oilfield axis)", JSON.stringify(map));
    const href = await page.getAttribute("#batch-csv", "href");
    const csv = await (await page.request.get(base + href)).text();
    check(csv.trim().split("\n").length === 10 && /^index,job_id/.test(csv), "batch summary CSV downloads", csv.slice(0, 80));
    const listed = await page.$$eval("#batch-list tbody tr[data-batch]", (r) => r.map((x) => x.textContent));
    check(listed.length === 1 && /succeeded/.test(listed[0]) && /stick-slip map/.test(listed[0]), "batch listed with its status and label", listed.join(" | "));
    // the list is the server's (GET /api/v1/batches), not only what this browser remembers
    await page.evaluate(() => localStorage.removeItem("drilldyn.batches"));
    await page.click("#tab-history");
    await page.click("#tab-batches");
    await page.waitForFunction(() => document.querySelectorAll("#batch-list tbody tr[data-batch]").length > 0, null, { timeout: 10000 });
    const relisted = await page.$$eval("#batch-list tbody tr[data-batch]", (r) => r.map((x) => x.textContent));
    check(relisted.length === 1 && /stick-slip map/.test(relisted[0]), "batch listed from the server after the browser forgot it", relisted.join(" | "));
    await shot(page, "16-batches-stick-slip-map");
  } catch (e) { fail("batches", e); }

  console.log("# " + ((Date.now() - t0) / 1000).toFixed(1) + " s");
  // 5. the printable report of a job
  try {
    await page.selectOption("#units", "si");
    await page.click("#tab-analysis");
    await page.selectOption("#kind", "modal.axial");
    await page.dispatchEvent("#kind", "change");
    await page.click("#kind-example-model");
    await page.click("#run");
    await waitStatus(page, ["succeeded"], 30000);
    await page.click("#report-open");
    await page.waitForSelector("#report figure.plot");
    const rep = await page.evaluate(() => ({ params: [...document.querySelectorAll("#report-params tbody tr")].map((r) => r.textContent),
      meta: document.getElementById("report-meta").textContent, main: getComputedStyle(document.querySelector("main")).display,
      pipes: document.querySelectorAll("#report svg.report-sketch rect.pipe").length, secs: [...document.querySelectorAll("#report-sections tbody tr")].map((r) => r.textContent),
      modes: document.querySelectorAll("#report #modes-table tbody tr").length,
      ends: [...document.querySelectorAll("#report-ends tr")].map((r) => r.textContent) }));
    check(rep.params.some((r) => /max_frequency\s*30 Hz/.test(r)) && rep.params.some((r) => /modes\s*7/.test(r)), "report: inputs with their units", rep.params.join(" | "));
    check(/modal\.axial/.test(rep.meta) && /headline\s*f1 1\.194 Hz/.test(rep.meta) && rep.main === "none", "report: job and headline, on a page of its own", rep.meta.slice(0, 300));
    // Table 3.1's string: 7 sections, the first 5 m long with a 12 in (304.8 mm) OD
    check(rep.pipes === 7 && rep.secs.length === 7 && /^1s15304\.8/.test(rep.secs[0].replace(/\s/g, "")), "report: model sketch and sections table with units", JSON.stringify(rep.secs.slice(0, 2)));
    check(rep.modes === 7, "report: the result's table", rep.modes);
    // the hook of Table 3.1: 23765 kg on 1e7 N/m
    check(rep.ends.some((r) => /top\.axial\.mass\s*23765 kg/.test(r)) && rep.ends.some((r) => /top\.axial\.stiffness\s*1e\+?7 N\/m/.test(r)), "report: the ends with their units", rep.ends.join(" | "));
    const rf = await figures(page, "#report");
    plotsOk("report", rf, false);
    await shot(page, "16-report-screen");
    await page.emulateMedia({ media: "print" });
    const pr = await page.evaluate(() => ({ header: getComputedStyle(document.querySelector("body > header")).display, report: getComputedStyle(document.getElementById("report")).display,
      buttons: getComputedStyle(document.getElementById("report-print").parentElement).display }));
    check(pr.header === "none" && pr.report === "block" && pr.buttons === "none", "print stylesheet: only the report prints", JSON.stringify(pr));
    await shot(page, "16-report-print-media");
    const pdf = await page.pdf({ format: "A4", printBackground: true });
    writeFileSync(path.join(shots, "16-report.pdf"), pdf);
    check(pdf.subarray(0, 5).toString() === "%PDF-" && pdf.length > 20000, "report prints to PDF (" + pdf.length + " bytes)");
    await page.emulateMedia({ media: "screen" });
    await page.click("#report-close");
    check(await page.isVisible("#result-area figure.plot") && await page.isHidden("#report"), "closing the report returns to the result");
  } catch (e) { fail("printable report", e); }

  console.log("# " + ((Date.now() - t0) / 1000).toFixed(1) + " s");
  // 6. history: model name and headline result
  try {
    await page.click("#tab-history");
    await page.waitForSelector("#history tbody tr");
    // every succeeded job's headline (fetched two at a time from the results)
    await page.waitForFunction(() => [...document.querySelectorAll("#history tbody tr")].every((r) => r.querySelector("td.headline").dataset.done ||
      !/^succeeded/.test(r.children[5].textContent)), null, { timeout: 20000 });
    const rows = await page.$$eval("#history tbody tr", (r) => r.map((x) => ({ kind: x.children[2].textContent, model: x.querySelector(".model-name").textContent, head: x.querySelector(".headline").textContent })));
    const ma = rows.find((r) => r.kind === "modal.axial");
    check(!!ma && /example of modal\.axial/.test(ma.model) && /^f1 \d+\.\d{3} Hz/.test(ma.head), "history shows the model name and the headline result", JSON.stringify(ma));
    await shot(page, "16-history");
  } catch (e) { fail("history", e); }

  check(errors.length === 0, "no console errors", errors.slice(0, 6).join(" | "));
}

const t0 = Date.now();
const watchdog = setTimeout(() => { console.log("not ok - issue 16 browser suite finished within 150 s"); s.cleanup().finally(() => process.exit(1)); }, 150000);
try { await main(); } catch (e) { fail("issue 16 browser suite", e); }
clearTimeout(watchdog);
await s.cleanup();
console.log(`# browser (issue 16): ${tally.passed} passed, ${tally.failed} failed in ${((Date.now() - t0) / 1000).toFixed(1)} s; screenshots in ${shots}`);
process.exit(tally.failed || !tally.passed ? 1 : 0);
