// tests/browser/test_static_banner.mjs: a dashboard served without its chart library (the
// uPlot files of static/vendor/ missing, as after a copy of static/ without `make`) shows a
// clear banner instead of empty charts, and the complete one shows none. Debian's headless
// Chromium through playwright-core, the real server on an ephemeral port, one TAP-like line
// per check.
import { spawn } from "node:child_process";
import { mkdtempSync, mkdirSync, rmSync, copyFileSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { createRequire } from "node:module";

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, "../..");
const bin = path.resolve(root, process.env.DRILLDYN_BIN || "build/drilldyn");
const chromePath = process.env.DRILLDYN_CHROMIUM || "/usr/bin/chromium";
let failed = 0;
const check = (cond, name, why) => { if (!cond) failed++; console.log((cond ? "ok - " : "not ok - ") + name + (!cond && why ? ": " + why : "")); };
const tmp = mkdtempSync(path.join(tmpdir(), "drilldyn-banner-"));
const servers = [];

function startServer(name, config) {
  return new Promise((resolve, reject) => {
    const data = path.join(tmp, name);
    mkdirSync(data);
    const args = ["--listen", "127.0.0.1:0", "--data", data, "--workers", "1"];
    if (config) { writeFileSync(data + ".conf", config); args.push("--config", data + ".conf"); }
    const s = spawn(bin, args, { cwd: root, stdio: ["ignore", "pipe", "ignore"] });
    servers.push(s);
    let out = "";
    const t = setTimeout(() => reject(new Error("no address in 15 s")), 15000);
    s.on("exit", (c) => { clearTimeout(t); reject(new Error("server exited with " + c)); });
    s.stdout.on("data", (d) => { out += d; const m = /^listening on (http:\/\/\S+)/m.exec(out); if (m) { clearTimeout(t); resolve(m[1]); } });
  });
}

let context = null;
try {
  const part = path.join(tmp, "static");
  mkdirSync(part);
  for (const f of ["index.html", "app.js", "style.css"]) copyFileSync(path.join(root, "static", f), path.join(part, f));
  const full = await startServer("full");
  const bare = await startServer("bare", "static = " + part + "\n");
  const chromium = createRequire(import.meta.url)(path.join(root, "node_modules/playwright-core")).chromium;
  context = await chromium.launchPersistentContext(path.join(tmp, "profile"), {
    executablePath: chromePath, headless: true,
    args: ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking"], timeout: 30000,
  });
  const page = context.pages()[0] || await context.newPage();
  page.setDefaultTimeout(15000);
  await page.goto(bare + "/", { waitUntil: "load" });
  await page.waitForSelector("#static-banner:not([hidden])", { timeout: 10000 }).catch(() => null);
  const text = await page.evaluate(() => { const b = document.getElementById("static-banner"); return b && !b.hidden ? b.textContent : ""; });
  check(/Charts are unavailable/.test(text) && /make install/.test(text), "without static/vendor the page shows the charts banner", JSON.stringify(text));
  await page.goto(full + "/", { waitUntil: "load" });
  await page.waitForFunction(() => document.querySelectorAll("#kind option").length > 0);
  check(await page.evaluate(() => typeof uPlot === "function" && document.getElementById("static-banner").hidden),
    "the complete dashboard loads uPlot and shows no banner");
} catch (e) {
  check(false, "the banner test runs", String(e && e.message ? e.message : e).split("\n")[0]);
} finally {
  try { if (context) await context.close(); } catch (e) { /* gone */ }
  for (const s of servers) if (s.exitCode === null) s.kill("SIGTERM");
  rmSync(tmp, { recursive: true, force: true });
}
process.exit(failed ? 1 : 0);
