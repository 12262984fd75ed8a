"""tests/http/test_submit.py: build/drilldyn-submit against the live server: a job file and a
sweep batch with their result files, a refused request, retries on 503 and resuming after a
network cut (through a small proxy in this test that answers 503 or drops connections on
demand), --no-wait then --resume."""
import http.client
import http.server
import json
import os
import subprocess
import sys
import tempfile
import threading
import time

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import BIN, Server, axial, check, done, AXIAL_HZ  # noqa: E402

SUBMIT = os.environ.get("DRILLDYN_SUBMIT", os.path.join(os.path.dirname(BIN) or ".", "drilldyn-submit"))
tmp = tempfile.TemporaryDirectory(prefix="drilldyn-submit-")
srv = Server(workers=1).start()


class Proxy(http.server.ThreadingHTTPServer):
    daemon_threads = True
    fail_posts = 0      # answer this many POSTs with 503 Retry-After: 1
    cut_until = 0.0     # drop every connection until this time
    seen_503 = 0
    seen_cut = 0


class Handler(http.server.BaseHTTPRequestHandler):
    def log_message(self, *a):
        pass

    def relay(self):
        p = self.server
        n = int(self.headers.get("Content-Length") or 0)
        body = self.rfile.read(n) if n else None
        if time.time() < p.cut_until:
            p.seen_cut += 1
            self.close_connection = True
            self.connection.close()
            return
        if self.command == "POST" and p.fail_posts > 0:
            p.fail_posts -= 1
            p.seen_503 += 1
            msg = b'{"error":{"code":"queue_full","message":"full"}}'
            self.send_response(503)
            self.send_header("Retry-After", "1")
            self.send_header("Content-Length", str(len(msg)))
            self.end_headers()
            self.wfile.write(msg)
            return
        c = http.client.HTTPConnection("127.0.0.1", srv.port, timeout=70)
        hd = {k: v for k, v in self.headers.items() if k.lower() in ("content-type", "authorization")}
        c.request(self.command, self.path, body=body, headers=hd)
        r = c.getresponse()
        data = r.read()
        self.send_response(r.status)
        for k, v in r.getheaders():
            if k.lower() in ("content-type", "retry-after"):
                self.send_header(k, v)
        self.send_header("Content-Length", str(len(data)))
        self.end_headers()
        self.wfile.write(data)
        c.close()

    do_GET = do_POST = do_DELETE = relay


proxy = Proxy(("127.0.0.1", 0), Handler)
threading.Thread(target=proxy.serve_forever, daemon=True).start()
direct = "http://127.0.0.1:%d" % srv.port
via = "http://127.0.0.1:%d" % proxy.server_address[1]


def run(args, timeout=60):
    return subprocess.run([SUBMIT] + args, capture_output=True, timeout=timeout)


def write(name, obj):
    path = os.path.join(tmp.name, name)
    with open(path, "w") as f:
        f.write(obj if isinstance(obj, str) else json.dumps(obj))
    return path


if not check("drilldyn-submit exists (built by the Makefile rule $(BUILD)/drilldyn-submit)",
             os.access(SUBMIT, os.X_OK), SUBMIT):
    proxy.shutdown()
    srv.stop()
    done()
p = run(["--help"])
check("--help prints the usage and exits 0", p.returncode == 0 and b"--server URL" in p.stdout, p)
p = run([])
check("no file is a usage error (exit 2)", p.returncode == 2, p.returncode)

# ---- a job file ------------------------------------------------------------------------------
out = os.path.join(tmp.name, "job")
p = run(["--server", direct, "--out", out, write("job.json", axial())])
check("a job file is submitted, watched and exits 0", p.returncode == 0, (p.returncode, p.stderr[-400:]))
jid = p.stdout.decode().split()[1] if p.stdout.startswith(b"job ") else ""
check("stdout names the job", jid.startswith("j"), p.stdout)
try:
    with open(os.path.join(out, jid + ".json")) as f:
        res = json.load(f)
    hz = [m["frequency_hz"] for m in res["modes"]]
except (OSError, ValueError, KeyError) as e:
    hz = str(e)
check("the result JSON is written, with thesis Table 3.2's frequencies (rel 1e-3)",
      isinstance(hz, list) and len(hz) == 7 and all(abs(a - b) <= 1e-3 * b for a, b in zip(hz, AXIAL_HZ)), hz)
check("the result CSV is written", os.path.getsize(os.path.join(out, jid + ".csv")) > 0 if jid else False)
check("progress goes to stderr", b"succeeded" in p.stderr, p.stderr[-300:])

bad = axial()
bad["model"]["sections"][0]["length"] = "-1 m"
p = run(["--server", direct, "--out", out, write("bad.json", bad)])
check("a refused job exits 2 and says why, naming the field",
      p.returncode == 2 and b"model.sections[0].length" in p.stderr, (p.returncode, p.stderr))

# ---- a sweep batch ----------------------------------------------------------------------------
out = os.path.join(tmp.name, "batch")
sweep = write("sweep.csv", "model.sections[0].length,params.modes\n5 m,3\n6 m,3\n7 m,3\n")
p = run(["--server", direct, "--out", out, "--sweep", sweep, "--all-results", write("base.json", axial())])
check("a sweep batch is submitted and exits 0", p.returncode == 0 and p.stdout.startswith(b"batch b"),
      (p.returncode, p.stdout, p.stderr[-400:]))
try:
    with open(os.path.join(out, "summary.csv")) as f:
        rows = f.read().strip().split("\n")
except OSError as e:
    rows = [str(e)]
check("summary.csv has a header and one row per case", len(rows) == 4 and rows[0].startswith("index,job_id"), rows)
files = sorted(x for x in os.listdir(out) if x.startswith("case-"))
check("--all-results writes every case's result", len(files) == 3, files)
check("batch.json is written", os.path.exists(os.path.join(out, "batch.json")))

# ---- retries on 503 ---------------------------------------------------------------------------
proxy.fail_posts = 2
out = os.path.join(tmp.name, "retry")
t = time.time()
p = run(["--server", via, "--out", out, write("job2.json", axial(length_m="5.5 m"))])
check("two 503 answers are retried after Retry-After and the job still succeeds",
      p.returncode == 0 and proxy.seen_503 == 2 and time.time() - t >= 2, (p.returncode, proxy.seen_503, p.stderr[-400:]))
check("the retries are reported on stderr", p.stderr.count(b"503, retrying") == 2, p.stderr[-400:])

# ---- a network cut while watching a batch ----------------------------------------------------
out = os.path.join(tmp.name, "cut")
body = {"jobs": [axial(length_m="%g m" % (5.6 + 0.01 * i), modes=3) for i in range(6)]}
proc = subprocess.Popen([SUBMIT, "--server", via, "--out", out, write("b2.json", body)],
                        stdout=subprocess.PIPE, stderr=subprocess.PIPE)
time.sleep(0.3)
proxy.cut_until = time.time() + 3
try:
    so, se = proc.communicate(timeout=60)
except subprocess.TimeoutExpired:
    proc.kill()
    so, se = proc.communicate()
check("a 3 s network cut while watching is retried and the batch's results arrive",
      proc.returncode == 0 and proxy.seen_cut > 0 and os.path.exists(os.path.join(out, "summary.csv")),
      (proc.returncode, proxy.seen_cut, se[-400:]))

# ---- --no-wait, then --resume -------------------------------------------------------------------
out = os.path.join(tmp.name, "resume")
p = run(["--server", direct, "--out", out, "--no-wait", write("job3.json", axial(length_m="5.7 m"))])
check("--no-wait records the submission and exits 0",
      p.returncode == 0 and os.path.exists(os.path.join(out, "submission.json")), (p.returncode, p.stderr))
p = run(["--server", direct, "--out", out, "--resume"])
jid = json.load(open(os.path.join(out, "submission.json")))["id"]
check("--resume watches it to the end and writes the result",
      p.returncode == 0 and os.path.exists(os.path.join(out, jid + ".json")), (p.returncode, p.stderr[-300:]))
p = run(["--server", "http://127.0.0.1:1", "--out", out, "--timeout", "2", write("job4.json", axial())])
check("an unreachable server makes it give up after --timeout (exit 3)", p.returncode == 3, (p.returncode, p.stderr[-200:]))
proxy.shutdown()
srv.stop()
done()
