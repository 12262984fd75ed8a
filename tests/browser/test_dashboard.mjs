// tests/browser/test_dashboard.mjs: drives the real dashboard in Debian's headless Chromium
// (playwright-core, never a downloaded browser) against the real server on an ephemeral port
// with a temporary data directory. One "ok - ..." / "not ok - ..." line per check; exits
// non-zero on any failure, including a browser or server that cannot start.
// Screenshots of each view go to $DRILLDYN_SCREENSHOTS or <dir of $DRILLDYN_BIN>/screenshots.
import { spawn } from "node:child_process";
import { mkdtempSync, mkdirSync, rmSync, writeFileSync, readFileSync } from "node:fs";
import { tmpdir } from "node:os";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { createRequire } from "node:module";

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, "../..");
const bin = path.resolve(root, process.env.DRILLDYN_BIN || "build/drilldyn");
const shots = process.env.DRILLDYN_SCREENSHOTS || path.join(path.dirname(bin), "screenshots");
const chromePath = process.env.DRILLDYN_CHROMIUM || "/usr/bin/chromium";

let failed = 0, passed = 0;
function check(cond, name, why) {
  if (cond) { passed++; console.log("ok - " + name); } else { failed++; console.log("not ok - " + name + (why ? ": " + why : "")); }
  return cond;
}
const close = (a, b, rel) => Math.abs(a - b) <= rel * Math.abs(b);

let server = null, context = null;
const tmp = mkdtempSync(path.join(tmpdir(), "drilldyn-web-"));
async function cleanup() {
  try { if (context) await context.close(); } catch (e) { /* already gone */ }
  if (server && server.exitCode === null) server.kill("SIGTERM");
  try { rmSync(tmp, { recursive: true, force: true }); } catch (e) { /* best effort */ }
}
function fail(name, e) { check(false, name, String(e && e.message ? e.message : e).split("\n")[0]); }

function startServer() {
  return new Promise((resolve, reject) => {
    const data = path.join(tmp, "data");
    mkdirSync(data);
    server = spawn(bin, ["--listen", "127.0.0.1:0", "--data", data, "--workers", "2"], { cwd: root, stdio: ["ignore", "pipe", "pipe"] });
    let out = "";
    const t = setTimeout(() => reject(new Error("server did not print its address in 15 s")), 15000);
    server.on("error", (e) => { clearTimeout(t); reject(e); });
    server.on("exit", (c) => { clearTimeout(t); reject(new Error("server exited with " + c)); });
    server.stderr.on("data", () => {});
    server.stdout.on("data", (d) => {
      out += d;
      const m = /^listening on (http:\/\/\S+)/m.exec(out);
      if (m) { clearTimeout(t); resolve(m[1]); }
    });
  });
}

// Fill a text input and commit it the way a user does (change event on leaving the field).
async function put(page, dataPath, value) {
  const loc = page.locator(`[data-path="${dataPath}"]`);
  await loc.fill(String(value));
  await loc.dispatchEvent("change");
}
async function shot(page, name) {
  await page.screenshot({ path: path.join(shots, name + ".png"), fullPage: true });
}
// Saturated pixels of a plot canvas: the series colours are saturated, while the axes, grid,
// text and the pale rpm bands are grey or nearly white, so a drawn curve gives many.
async function curvePixels(page, figureIndex) {
  return page.evaluate((i) => {
    const figs = document.querySelectorAll("#result-area figure.plot");
    const f = figs[i];
    if (!f) return -1;
    const c = f.querySelector("canvas");
    if (!c) return -2;
    const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let k = 0; k < d.length; k += 4) if (d[k + 3] > 128 && Math.max(d[k], d[k + 1], d[k + 2]) - Math.min(d[k], d[k + 1], d[k + 2]) > 60) n++;
    return n;
  }, figureIndex);
}
async function waitStatus(page, statuses, ms) {
  await page.waitForFunction((s) => s.includes(document.getElementById("run-status").dataset.status), statuses, { timeout: ms });
}

async function main() {
  mkdirSync(shots, { recursive: true });
  let base;
  try { base = await startServer(); check(true, "server starts on an ephemeral port"); } catch (e) { fail("server starts on an ephemeral port", e); return; }

  let chromium;
  try {
    chromium = createRequire(import.meta.url)(path.join(root, "node_modules/playwright-core")).chromium;
  } catch (e) { fail("playwright-core is installed (mk/deps-web.sh)", e); return; }
  try {
    // A fresh profile each run; the flags keep Chromium off the network and quiet.
    context = await chromium.launchPersistentContext(path.join(tmp, "profile"), {
      executablePath: chromePath, headless: true, acceptDownloads: true, viewport: { width: 1280, height: 900 },
      args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
        "--disable-component-update", "--disable-sync"],
      timeout: 30000,
    });
    check(true, "headless chromium starts");
  } catch (e) { fail("headless chromium starts (" + chromePath + ")", e); return; }
  const page = context.pages()[0] || await context.newPage();
  const pageErrors = [];
  page.on("pageerror", (e) => pageErrors.push(e.message));
  page.setDefaultTimeout(15000);

  // 1. first paint, kinds and the charting library, all from the server itself.
  const external = [];
  page.on("request", (r) => { if (!r.url().startsWith(base) && !r.url().startsWith("data:") && !r.url().startsWith("blob:")) external.push(r.url()); });
  try {
    await page.goto(base + "/", { waitUntil: "load" });
    // the paint entry may be recorded just after "load": wait for it (its time is what counts)
    const fcp = await page.waitForFunction(() => { const e = performance.getEntriesByName("first-contentful-paint")[0]; return e ? e.startTime : null; },
      null, { timeout: 5000 }).then((h) => h.jsonValue()).catch(() => null);
    check(fcp !== null && fcp < 1000, "first contentful paint under 1 s on localhost (" + Math.round(fcp) + " ms)", "fcp " + fcp + " ms");
    await page.waitForFunction(() => document.querySelectorAll("#kind option").length >= 13);
    check(true, "job kinds listed from /api/v1/kinds");
    check(await page.evaluate(() => typeof uPlot === "function"), "uPlot served locally from /vendor/");
    await shot(page, "01-drillstring-example");
  } catch (e) { fail("dashboard loads", e); }

  // 2. build the string of Table 3.1 from scratch, run modal.axial, see Table 3.2.
  try {
    await page.click("#model-new");
    await put(page, "model.material.youngs_modulus", "210 GPa");
    await put(page, "model.material.density", "7800 kg/m3");
    // Table 3.1 gives radii in inches: R_o 6.0 4.0 2.5 3.0 4.0 4.5 5.5, R_i 1.4; lengths in m.
    const ro = [6.0, 4.0, 2.5, 3.0, 4.0, 4.5, 5.5], len = [5, 5, 200, 200, 50, 40, 30];
    for (let i = 0; i < 7; i++) {
      await page.click("#add-section");
      await put(page, `model.sections[${i}].length`, len[i]);
      await put(page, `model.sections[${i}].outer_diameter`, 2 * ro[i] + " in");
      await put(page, `model.sections[${i}].inner_diameter`, "2.8 in");
    }
    await page.selectOption('[data-path="model.top.axial"]', "springs");
    await put(page, "model.top.axial.mass", 23765);
    await put(page, "model.top.axial.stiffness", "1e7");
    await put(page, "model.top.axial.damping", 40000);
    await page.selectOption('[data-path="model.bit.axial"]', "free");
    const od = await page.inputValue('[data-path="model.sections[0].outer_diameter"]');
    check(close(Number(od), 304.8, 1e-9), "an OD typed as \"12 in\" shows as 304.8 mm in SI", od);
    await shot(page, "02-drillstring-table-3-1");
    await page.click("#tab-analysis");
    await page.selectOption("#kind", "modal.axial");
    await put(page, "params.modes", 7);
    await put(page, "params.max_frequency", "30 Hz");
    await page.click("#run");
    await page.waitForFunction(() => document.querySelectorAll("#modes-table tbody tr").length >= 7, null, { timeout: 30000 });
    const f = await page.$$eval("#modes-table td.freq", (tds) => tds.map((t) => Number(t.textContent)));
    // Table 3.2, IDSM column; mode 5 is printed 17.446 where the exact value is 17.466
    // (transposed digits, see tests/cases/axial-string-table-3-1.json). The page shows 3
    // decimals like the thesis: 1e-3 relative covers the printed rounding.
    const table32 = [1.194, 3.615, 7.293, 12.843, 17.466, 22.394, 26.701];
    check(f.length === 7 && table32.every((v, i) => close(f[i], v, 1e-3)), "modal.axial on the form-built string shows Table 3.2 frequencies", f.join(" "));
    const px = await curvePixels(page, 0);
    check(px > 200, "mode-shape plot drawn", "curve pixels " + px);
    await shot(page, "03-analysis-modal-axial");

    // PNG of a plot and JSON/CSV links of the result.
    const [dl] = await Promise.all([page.waitForEvent("download"), page.click("#result-area figure.plot button.png")]);
    const png = readFileSync(await dl.path());
    writeFileSync(path.join(shots, "03b-downloaded-plot.png"), png);
    check(png.subarray(1, 4).toString() === "PNG" && png.length > 2000, "plot downloads as PNG", "bytes " + png.length);
    const csvHref = await page.getAttribute('#result-area a[href$="format=csv"]', "href");
    const csv = await page.request.get(base + csvHref);
    check(csv.status() === 200 && (await csv.text()).length > 0, "result CSV link answers 200", "status " + csv.status());

    // the same request again is a cache hit, marked in the page and in the history.
    await page.click("#run");
    await page.waitForFunction(() => /cached/.test(document.getElementById("run-status").textContent));
    check(true, "identical request reported as a cached result");
  } catch (e) { fail("Table 3.1 string built in the form runs modal.axial", e); }

  // 3. units: oilfield shows the same string in ft, in, lbm, lbf/in.
  try {
    await page.click("#tab-model");
    await page.selectOption("#units", "oilfield");
    const v = async (p) => Number(await page.inputValue(`[data-path="${p}"]`));
    const len0 = await v("model.sections[0].length"), od0 = await v("model.sections[0].outer_diameter");
    const m = await v("model.top.axial.mass"), k = await v("model.top.axial.stiffness");
    // exact definitions: 1 ft = 0.3048 m, 1 in = 0.0254 m, 1 lbm = 0.45359237 kg, 1 lbf = 4.4482216152605 N;
    // the page shows 6 significant digits, so 1e-5 relative.
    check(close(len0, 5 / 0.3048, 1e-5), "5 m shows as 16.4042 ft", len0);
    check(close(od0, 12, 1e-5), "304.8 mm shows as 12 in", od0);
    check(close(m, 23765 / 0.45359237, 1e-5), "23765 kg shows in lbm", m);
    check(close(k, 1e7 * 0.0254 / 4.4482216152605, 1e-5), "1e7 N/m shows in lbf/in", k);
    const hdr = await page.textContent("#sections thead");
    check(/length \(ft\)/.test(hdr) && /OD \(in\)/.test(hdr), "table headings name the oilfield units", hdr);
    await shot(page, "04-drillstring-oilfield");
    // a bare number typed in oilfield is in feet
    await put(page, "model.sections[0].length", "32.8084");
    await page.selectOption("#units", "si");
    const back = await v("model.sections[0].length");
    check(close(back, 32.8084 * 0.3048, 1e-5), "32.8084 ft typed in oilfield is 10 m in SI", back);
    await put(page, "model.sections[0].length", "5");
  } catch (e) { fail("unit switching", e); }

  // 3a. oilfield damping and rotational units of the model (display only: the model goes in SI).
  try {
    await page.click("#tab-model");
    await page.selectOption("#units", "oilfield");
    const hdr = await page.textContent("#components thead");
    check(/damping \(lbf\*s\/in\)/.test(hdr), "component damping heading in lbf*s/in in oilfield", hdr);
    // 40000 N*s/m of the hook; 1 lbf*s/in = 4.4482216152605/0.0254 N*s/m exactly, 6 digits shown
    const c = Number(await page.inputValue('[data-path="model.top.axial.damping"]'));
    check(close(c, 40000 * 0.0254 / 4.4482216152605, 1e-5), "40000 N*s/m shows in lbf*s/in", c);
    // the rotary table's inertia, stiffness and damping in lbm*ft2, lbf*ft/rad, lbf*ft*s/rad
    await page.selectOption('[data-path="model.top.torsional"]', "springs");
    const units = await page.$$eval('[data-path^="model.top.torsional."]', (ii) => ii.map((i) => i.parentElement.querySelector(".unit").textContent));
    check(units.join(",") === "lbm*ft2,lbf*ft/rad,lbf*ft*s/rad", "rotational quantities in oilfield units", units.join(","));
    await put(page, "model.top.torsional.damping", "100");
    await page.selectOption("#units", "si");
    // 1 lbf*ft = 4.4482216152605 * 0.3048 N*m exactly; 6 digits shown
    const cr = Number(await page.inputValue('[data-path="model.top.torsional.damping"]'));
    check(close(cr, 100 * 4.4482216152605 * 0.3048, 1e-5), "100 lbf*ft*s/rad typed in oilfield is 135.582 N*m*s/rad", cr);
    await page.selectOption('[data-path="model.top.torsional"]', "");
  } catch (e) { fail("oilfield damping units", e); }

  // 3c. parameter fields of the analysis form convert with the switch and are sent with their
  // unit; the same job in oilfield and SI parameters gives the same result.
  try {
    await page.click("#tab-analysis");
    await page.selectOption("#kind", "whirl.lumped");
    await page.dispatchEvent("#kind", "change");
    const pv = async (p) => Number(await page.inputValue(`[data-path="${p}"]`));
    const unitOf = (p) => page.textContent(`[data-unit-for="${p}"]`);
    const si = { clearance: await pv("params.clearance"), mass: await pv("params.mass"), force: await pv("params.unbalance_force") };
    check(si.clearance === 5 && (await unitOf("params.clearance")) === "mm" && si.mass === 1095, "example parameters shown in SI (5 mm, 1095 kg)", JSON.stringify(si));
    await page.selectOption("#units", "oilfield");
    const of = { clearance: await pv("params.clearance"), mass: await pv("params.mass"), force: await pv("params.unbalance_force"),
      stiffness: await pv("params.stiffness") };
    // exact definitions (1 in = 25.4 mm, 1 lbm = 0.45359237 kg, 1 lbf = 4.4482216152605 N); 6 digits shown: 1e-5
    check(close(of.clearance, 5 / 25.4, 1e-5) && (await unitOf("params.clearance")) === "in", "clearance converts to in with the switch", of.clearance);
    check(close(of.mass, 1095 / 0.45359237, 1e-5) && (await unitOf("params.mass")) === "lbm", "mass converts to lbm", of.mass);
    check(close(of.force, 1000 / 4.4482216152605, 1e-5), "unbalance force converts to lbf", of.force);
    check(close(of.stiffness, 213124.5 * 0.0254 / 4.4482216152605, 1e-5), "stiffness converts to lbf/in", of.stiffness);
    // a value typed in oilfield is in the shown unit
    await put(page, "params.clearance", String(5 / 25.4));
    const req = await page.evaluate(() => buildRequest().params);
    check(/ in$/.test(req.clearance) && / lbm$/.test(req.mass) && / lbf$/.test(req.unbalance_force), "parameters sent with their oilfield unit strings", JSON.stringify(req));
    const runResult = async () => {
      await page.click("#run");
      await waitStatus(page, ["succeeded", "failed", "rejected"], 30000);
      const st = await page.textContent("#run-status");
      console.log("# " + st);
      const id = (/ (j[0-9a-f]+):/.exec(st) || [])[1];
      return (await page.request.get(base + "/api/v1/jobs/" + id + "/result")).json();
    };
    const rOil = await runResult();
    await page.waitForSelector("#result-area table.kv");
    // the closed-form whirl radius (SI result field whirl_radius_m) shown in inches
    const kvIn = await page.$$eval("#result-area table.kv tr", (rs) => rs.map((r) => [r.cells[0].textContent, r.cells[1].textContent]).find((x) => x[0] === "whirl_radius (in)"));
    check(!!kvIn && close(Number(kvIn[1]), rOil.closed_form.whirl_radius_m / 0.0254, 1e-5), "result table converts whirl_radius_m to in", JSON.stringify(kvIn));
    // the orbit spectrum is the result's (Welch, engine), not the page's: its peak is the whirl
    // speed the simulation measured in the time domain (eq. 5.42), within two bins
    const sp = (rOil.simulation || {}).spectrum || {}, f = sp.frequency_hz || [], p = sp.psd_m2_hz || [];
    const kPeak = p.indexOf(Math.max(...p)), df = f.length > 1 ? f[1] - f[0] : NaN;
    check(f.length > 16 && Math.abs(f[kPeak] - rOil.simulation.whirl_speed_hz) <= 2 * df, "whirl.lumped result carries the orbit spectrum, peak at the whirl speed",
      f[kPeak] + " Hz vs " + rOil.simulation.whirl_speed_hz + " Hz, bin " + df);
    const spFig = await page.$$eval("#result-area figure.plot figcaption span", (s) => s.findIndex((x) => /^Spectrum of the steady orbit/.test(x.textContent)));
    const spPx = spFig >= 0 ? await curvePixels(page, spFig) : -1;
    check(spPx > 100, "the result's orbit spectrum plotted", "figure " + spFig + ", curve pixels " + spPx);
    await page.selectOption("#units", "si");
    check(close(await pv("params.clearance"), 5, 1e-9), "clearance back to 5 mm in SI", await pv("params.clearance"));
    const rSi = await runResult();
    const a = rOil.closed_form || {}, b = rSi.closed_form || {};
    const keys = Object.keys(b).filter((k) => typeof b[k] === "number");
    // the oilfield strings carry 12 digits: the SI values agree to 1e-10, the results far better than 1e-6
    check(keys.length > 0 && keys.every((k) => close(a[k], b[k], 1e-6) || Math.abs(a[k] - b[k]) < 1e-12), "the same whirl.lumped result from oilfield and SI parameters",
      keys.map((k) => k + " " + a[k] + "/" + b[k]).join(", "));
    // a unit of the wrong dimension goes to the server as typed; its 422 shows at the field
    await put(page, "params.clearance", "5 kg");
    await page.click("#run");
    await page.waitForSelector('[data-path="params.clearance"][aria-invalid="true"]');
    const pmsg = await page.$eval('[data-path="params.clearance"]', (i) => { const m = i.parentElement.querySelector(".field-error"); return m ? m.textContent : ""; });
    check(/clearance/.test(pmsg) && /kg|unit|length/.test(pmsg), "a parameter's 422 shown next to it", pmsg);
    await put(page, "params.clearance", "5");
    await page.selectOption("#units", "oilfield");
    await shot(page, "04c-analysis-params-oilfield");
    await page.selectOption("#units", "si");
  } catch (e) { fail("parameter fields convert", e); }
  try { await page.selectOption("#kind", "modal.axial"); await page.dispatchEvent("#kind", "change"); } catch (e) { fail("back to modal.axial", e); }

  // 3b. save the model as JSON and load it back; components drawn on the sketch.
  try {
    await page.click("#tab-model");
    const [dl] = await Promise.all([page.waitForEvent("download"), page.click("#model-save")]);
    const file = path.join(tmp, "saved.json");
    await dl.saveAs(file);
    const saved = JSON.parse(readFileSync(file, "utf8"));
    // saved in SI: 12 in = 0.3048 m exactly, 2.8 in = 0.07112 m
    check(saved.sections.length === 7 && close(saved.sections[0].outer_diameter, 0.3048, 1e-12) && close(saved.sections[6].inner_diameter, 0.07112, 1e-12),
      "model saved as JSON in SI", JSON.stringify(saved.sections[0]));
    await page.click("#model-new");
    check((await page.$$("#sections tbody tr")).length === 0, "empty model has no sections");
    await page.setInputFiles("#model-file", file);
    await page.waitForFunction(() => document.querySelectorAll("#sections tbody tr").length === 7);
    check(close(Number(await page.inputValue('[data-path="model.sections[6].outer_diameter"]')), 279.4, 1e-9), "saved model loads back");
    await page.selectOption("#preset", "modal.lateral");
    await page.click("#preset-load");
    const nComp = await page.$$eval("#components tbody tr", (r) => r.length);
    const nDrawn = await page.$$eval("#sketch rect.comp", (r) => r.length);
    check(nComp >= 3 && nDrawn === nComp, "thesis case with stabilizers: components listed and drawn on the sketch", nComp + " listed, " + nDrawn + " drawn");
    await shot(page, "04b-drillstring-lateral-bha");
    await page.setInputFiles("#model-file", file);
    await page.waitForFunction(() => document.querySelectorAll("#sections tbody tr").length === 7);
  } catch (e) { fail("save and load the model", e); }

  // 4. a 422 shows the server's message next to the offending field.
  try {
    await put(page, "model.sections[2].inner_diameter", "6 in");  // OD of section 3 is 5 in
    const req = await page.evaluate(() => JSON.stringify(buildRequest()));
    // the server's own answer, asked directly, is what the page must show
    const direct = await page.request.post(base + "/api/v1/jobs", { headers: { "Content-Type": "application/json" }, data: req });
    const err = (await direct.json()).error;
    check(direct.status() === 422 && !!err.path, "server answers 422 with a path", direct.status() + " " + JSON.stringify(err));
    await page.click("#tab-analysis");
    await page.click("#run");
    const sel = `[data-path="${err.path}"]`;
    await page.waitForSelector(sel + '[aria-invalid="true"]');
    const msg = await page.$eval(sel, (i) => { const m = i.parentElement.querySelector(".field-error"); return m ? m.textContent : ""; });
    check(msg === err.message, "422 message shown next to " + err.path, msg);
    check(await page.isVisible(sel), "the offending field is visible (view switched to it)");
    await shot(page, "05-error-422");
    await put(page, "model.sections[2].inner_diameter", "2.8 in");
  } catch (e) { fail("422 next to the field", e); }

  // 5. upload a log with progress and preview, map its columns, run identify.surface.
  try {
    // a 1.5 Hz motion of 1 mm amplitude (acceleration -w^2 x) with a 20 kN hookload swing
    const rows = ["# synthetic surface log: hookload (kN) and acceleration (m/s2) at 100 Hz", "t,hookload,acc"];
    const w = 2 * Math.PI * 1.5;
    for (let i = 0; i < 2048; i++) {
      const t = i * 0.01;
      rows.push(`${t.toFixed(2)},${(1000 + 20 * Math.sin(w * t)).toFixed(4)},${(-w * w * 0.001 * Math.sin(w * t)).toFixed(6)}`);
    }
    const file = path.join(tmp, "surface.csv");
    writeFileSync(file, rows.join("\n") + "\n");
    await page.click("#tab-logs");
    await page.setInputFiles("#log-file", file);
    await page.waitForFunction(() => !!document.getElementById("upload-status").dataset.upload);
    const prog = await page.$eval("#upload-progress", (p) => p.value);
    check(prog === 1, "upload progress bar reaches the end", prog);
    const cols = await page.$$eval("#log-columns thead th", (ths) => ths.map((t) => t.textContent));
    check(cols.join(",") === "t,hookload,acc", "log columns previewed", cols.join(","));
    const first = await page.$$eval("#log-columns tbody tr:first-child td", (tds) => tds.map((t) => t.textContent));
    check(first[0] === "0.00" && first.length === 3, "first rows previewed", first.join(","));
    await page.selectOption("#map-kind", "identify.surface");
    await page.selectOption("#map-time", "t");
    await page.selectOption("#map-force", "hookload");
    await page.selectOption("#map-displacement", "");
    await page.selectOption("#map-acceleration", "acc");
    await shot(page, "06-logs-upload");
    await page.click("#map-apply");
    await page.click("#kind-example-model");   // the example's string carries the "surface" sensor
    const upId = await page.$eval("#upload-status", (s) => s.dataset.upload);
    check((await page.inputValue('[data-path="params.upload"]')) === upId, "upload id placed in the form");
    await page.click("#run");
    await waitStatus(page, ["succeeded", "failed", "rejected"], 30000);
    const st = await page.textContent("#run-status");
    check(/succeeded/.test(st), "identify.surface on the uploaded log succeeds", st);
    await page.waitForSelector("#result-area figure.plot canvas");
    const px0 = await curvePixels(page, 0), px1 = await curvePixels(page, 1);
    check(px0 > 200 && px1 > 200, "bit force and bit displacement plots drawn", px0 + " " + px1);
    await shot(page, "07-analysis-identify-surface");
  } catch (e) { fail("upload and identification", e); }

  // 5b. a contact-sensor log (eq. 7.23 turned round, as tests/http/test_whirlid_http.py): the bit
  // of radius R_b = 4.25 in at 470 rpm rolls backward on a 9 in hole (Omega = 470/60 - 18.5 Hz);
  // four sensors at 0, 90, 180, 270 deg give raw volts = 0.8 + 400 d (m), undone by a calibration.
  try {
    const RB = 0.10795, RH = 0.1143, dR = RH - RB, w = 2 * Math.PI * 470 / 60, W = 2 * Math.PI * (470 / 60 - 18.5);
    const ang = [0, 90, 180, 270].map((a) => a * Math.PI / 180);
    const rows = ["time,cs1,cs2,cs3,cs4"];
    for (let k = 0; k < 4000; k++) {
      const t = k / 1000, cx = -dR * Math.cos((W - w) * t), cy = -dR * Math.sin((W - w) * t), c2 = cx * cx + cy * cy;
      rows.push([t.toFixed(3), ...ang.map((a) => { const uc = Math.cos(a) * cx + Math.sin(a) * cy; return (0.8 + 400 * (uc + Math.sqrt(uc * uc - c2 + RH * RH) - RB)).toFixed(6); })].join(","));
    }
    const file = path.join(tmp, "contact.csv");
    writeFileSync(file, rows.join("\n") + "\n");
    await page.click("#tab-logs");
    await page.setInputFiles("#log-file", file);
    await page.waitForFunction(() => /contact\.csv/.test(document.getElementById("upload-status").textContent) && !!document.getElementById("upload-status").dataset.upload);
    await page.selectOption("#map-kind", "identify.whirl");
    await page.selectOption("#map-method", "contact_sensors");
    const cols = await page.$$eval("#map-sensors .map-sensor", (s) => s.map((x) => x.value));
    const angs = await page.$$eval("#map-sensors .map-angle", (s) => s.map((x) => Number(x.value)));
    check(cols.join(",") === "cs1,cs2,cs3,cs4" && angs.join(",") === "0,90,180,270", "four sensor columns mapped with evenly spaced angles", cols + " " + angs);
    // in oilfield a bare bit radius is in inches; the distances carry their unit
    await page.selectOption("#units", "oilfield");
    const bu = await page.textContent("#map-bit-radius + .unit");
    check(bu === "in", "mapping's bit radius unit follows the switch", bu);
    await page.fill("#map-bit-radius", "4.25");
    await page.fill("#map-rotation-speed", "470");
    await page.fill("#map-cal-output", "0.8, 2.4, 4, 5.6, 7.2");
    await page.fill("#map-cal-distance", "0, 4, 8, 12, 16 mm");
    await shot(page, "06b-logs-contact-sensors");
    await page.click("#map-apply");
    check((await page.inputValue('[data-path="params.method"]')) === "contact_sensors", "method contact_sensors placed in the form");
    check((await page.evaluate(() => buildRequest().params.bit_radius)) === "4.25 in", "bit radius sent as 4.25 in");
    await page.selectOption("#units", "si");
    const req = await page.evaluate(() => buildRequest().params);
    check(req.channels.sensors.length === 4 && req.calibration && req.calibration.distance.length === 5 && close(parseFloat(req.bit_radius), 107.95, 1e-9),
      "sensors, bit radius and calibration in the request", JSON.stringify({ ch: req.channels, br: req.bit_radius, cal: req.calibration }));
    await page.click("#run");
    await waitStatus(page, ["succeeded", "failed", "rejected"], 30000);
    const st = await page.textContent("#run-status");
    check(/succeeded/.test(st), "identify.whirl with contact sensors succeeds", st);
    const id = (/ (j[0-9a-f]+):/.exec(st) || [])[1];
    const r = await (await page.request.get(base + "/api/v1/jobs/" + id + "/result")).json();
    // exact distances: the least-squares circle is exact; 2 % as the HTTP test allows
    check(r.regime === "backward" && close(r.whirl_speed_hz, 470 / 60 - 18.5, 0.02) && close(r.whirl_radius_m, dR, 0.05), "backward whirl identified from the contact sensors",
      r.regime + " " + r.whirl_speed_hz + " " + r.whirl_radius_m);
    await page.waitForSelector("#result-area figure.plot canvas");
    const px0 = await curvePixels(page, 0), px1 = await curvePixels(page, 1);
    check(px0 > 100 && px1 > 100, "hole-centre orbit and spectrum drawn", px0 + " " + px1);
    await shot(page, "07b-analysis-identify-whirl-contact");
  } catch (e) { fail("contact-sensor log", e); }

  // 6. cancel a running job.
  try {
    await page.selectOption("#kind", "whirl.fem");
    await page.click("#kind-example-model");
    await page.click("#tab-analysis");
    await put(page, "params.duration", "60 s");
    await page.click("#run");
    await waitStatus(page, ["running"], 20000);
    check(await page.isVisible("#progress"), "progress bar shown while running");
    await shot(page, "08-analysis-running");
    await page.click("#cancel");
    await waitStatus(page, ["cancelled"], 10000);
    const id = (/ (j[0-9a-f]+):/.exec(await page.textContent("#run-status")) || [])[1];
    const j = await (await page.request.get(base + "/api/v1/jobs/" + id)).json();
    check(j.status === "cancelled", "running job cancelled from the page", JSON.stringify(j.status));
  } catch (e) { fail("cancel a running job", e); }

  // 7. other kinds draw their plots: Campbell with the safe-rpm window, whirl orbit.
  try {
    for (const [kind, title] of [["campbell.lateral", "09-analysis-campbell"], ["whirl.lumped", "10-analysis-whirl-lumped"], ["response.frequency", "11-analysis-frf"], ["buckling", "12-analysis-buckling"],
      ["shock_absorber", "12b-analysis-shock-absorber"], ["response.time", "12c-analysis-time-response"], ["whirl.kinematics", "12d-analysis-whirl-kinematics"],
      ["modal.lateral", "12e-analysis-modal-lateral"], ["modal.torsional", "12f-analysis-modal-torsional"]]) {
      await page.selectOption("#kind", kind);
      await page.dispatchEvent("#kind", "change");
      if (await page.isVisible("#kind-example-model")) await page.click("#kind-example-model");
      await page.click("#tab-analysis");
      await page.click("#run");
      await waitStatus(page, ["succeeded", "failed", "rejected"], 60000);
      const st = await page.textContent("#run-status");
      check(/succeeded/.test(st), kind + " example runs from the page", st);
      await page.waitForSelector("#result-area figure.plot canvas", { timeout: 10000 });
      const px = await curvePixels(page, 0);
      check(px > 100, kind + " result plotted", "curve pixels " + px);
      if (kind === "campbell.lateral") {
        const safe = await page.textContent(".safe-list");
        check(/^Safe rpm: \d/.test(safe), "Campbell diagram gives safe rpm windows", safe);
      }
      await shot(page, title);
    }
  } catch (e) { fail("other kinds plotted", e); }

  // 8. history: filters, cache hits marked, links.
  try {
    await page.click("#tab-history");
    await page.waitForSelector("#history tbody tr");
    const n = await page.$$eval("#history tbody tr", (r) => r.length);
    check(n >= 5, "history lists the jobs", n);
    check((await page.$$("#history .badge")).length >= 1, "cache hits marked in the history");
    await page.selectOption("#hist-kind", "modal.axial");
    await page.waitForFunction(() => [...document.querySelectorAll("#history tbody tr td:nth-child(3)")].every((t) => t.textContent === "modal.axial"));
    check(true, "history filtered by kind");
    await page.selectOption("#hist-kind", "");
    await page.selectOption("#hist-status", "cancelled");
    await page.waitForFunction(() => { const r = [...document.querySelectorAll("#history tbody tr td:nth-child(6)")]; return r.length >= 1 && r.every((t) => t.textContent.startsWith("cancelled")); });
    check(true, "history filtered by status");
    await page.selectOption("#hist-status", "");
    await page.waitForFunction(() => document.querySelectorAll("#history tbody tr").length >= 5);
    await shot(page, "13-history");
  } catch (e) { fail("history", e); }

  check(external.length === 0, "no request leaves the server (no CDN)", external.slice(0, 3).join(" "));
  check(pageErrors.length === 0, "no script errors in the page", pageErrors.slice(0, 3).join(" | "));
}

const watchdog = setTimeout(() => { console.log("not ok - browser suite finished within 150 s"); cleanup().finally(() => process.exit(1)); }, 150000);
try { await main(); } catch (e) { fail("browser suite", e); }
clearTimeout(watchdog);
await cleanup();
console.log(`# browser: ${passed} passed, ${failed} failed; screenshots in ${shots}`);
process.exit(failed || !passed ? 1 : 0);
