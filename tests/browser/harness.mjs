// tests/browser/harness.mjs: what a browser test file needs (not a test itself: run.sh runs
// test_*.mjs): TAP-like checks, the real server on an ephemeral port with a temporary data
// directory, Debian's headless Chromium through playwright-core, cleanup.
import { spawn } from "node:child_process";
import { mkdtempSync, mkdirSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { createRequire } from "node:module";

export const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), "../..");
export const bin = path.resolve(root, process.env.DRILLDYN_BIN || "build/drilldyn");
export const shots = process.env.DRILLDYN_SCREENSHOTS || path.join(path.dirname(bin), "screenshots");
const chromePath = process.env.DRILLDYN_CHROMIUM || "/usr/bin/chromium";

export const tally = { passed: 0, failed: 0 };
export function check(cond, name, why) {
  if (cond) { tally.passed++; console.log("ok - " + name); } else { tally.failed++; console.log("not ok - " + name + (why !== undefined ? ": " + why : "")); }
  return cond;
}
export function fail(name, e) { check(false, name, String(e && e.message ? e.message : e).split("\n")[0]); }

export function session(prefix) {
  const tmp = mkdtempSync(path.join(tmpdir(), prefix));
  const s = { tmp, server: null, context: null };
  s.startServer = () => new Promise((resolve, reject) => {
    const data = path.join(tmp, "data");
    mkdirSync(data);
    s.server = spawn(bin, ["--listen", "127.0.0.1:0", "--data", data, "--workers", "2"], { cwd: root, stdio: ["ignore", "pipe", "pipe"] });
    let out = "";
    const t = setTimeout(() => reject(new Error("server did not print its address in 15 s")), 15000);
    s.server.on("error", (e) => { clearTimeout(t); reject(e); });
    s.server.on("exit", (c) => { clearTimeout(t); reject(new Error("server exited with " + c)); });
    s.server.stderr.on("data", () => {});
    s.server.stdout.on("data", (d) => {
      out += d;
      const m = /^listening on (http:\/\/\S+)/m.exec(out);
      if (m) { clearTimeout(t); resolve(m[1]); }
    });
  });
  s.browser = async () => {
    const chromium = createRequire(import.meta.url)(path.join(root, "node_modules/playwright-core")).chromium;
    s.context = await chromium.launchPersistentContext(path.join(tmp, "profile"), {
      executablePath: chromePath, headless: true, acceptDownloads: true, viewport: { width: 1280, height: 900 },
      args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
        "--disable-component-update", "--disable-sync"],
      timeout: 30000,
    });
    return s.context.pages()[0] || await s.context.newPage();
  };
  s.cleanup = async () => {
    try { if (s.context) await s.context.close(); } catch (e) { /* already gone */ }
    if (s.server && s.server.exitCode === null) s.server.kill("SIGTERM");
    try { rmSync(tmp, { recursive: true, force: true }); } catch (e) { /* best effort */ }
  };
  return s;
}
