"""tests/http/test_access.py: access control and operations against the live server: API keys
(created by `drilldyn keys`, shown once, stored only as a hash), roles read/submit/admin, 401
and 403, revocation, per-key rate limits and job quotas (429 with Retry-After), auth off on
loopback with a warning and on elsewhere, CORS off by default and an allow-list, security
headers and the fixed set of static files, the configured cost cap (422 too_costly),
Prometheus /metrics, structured log lines, backup and integrity check."""
import json
import os
import select
import sqlite3
import subprocess
import sys
import tempfile
import time
import urllib.request

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import BIN, Server, axial, heavy, check, done, is_error  # noqa: E402

tmp = tempfile.TemporaryDirectory(prefix="drilldyn-access-")
data = tmp.name + "/data"
os.makedirs(data)


def keys(*args):
    return subprocess.run([BIN, "keys"] + list(args) + ["--data", data], capture_output=True, timeout=20)


p = keys("create", "--role", "read", "--label", "dashboard viewer")
read_key = p.stdout.decode().strip()
check("keys create prints a new key once on stdout", p.returncode == 0 and read_key.startswith("ddk_k"), p)
check("and says on stderr that it is shown only once", b"only this once" in p.stderr, p.stderr)
submit_key = keys("create", "--role", "submit").stdout.decode().strip()
admin_key = keys("create", "--role", "admin").stdout.decode().strip()
slow_key = keys("create", "--role", "submit", "--rate", "3").stdout.decode().strip()
quota_key = keys("create", "--role", "submit", "--max-active", "1").stdout.decode().strip()
check("keys are random and distinct", len({read_key, submit_key, admin_key, slow_key, quota_key}) == 5
      and len(read_key) > 50, read_key)
p = keys("create", "--role", "root")
check("an unknown role is a usage error", p.returncode == 2 and b"--role" in p.stderr, p)
db = open(data + "/drilldyn.db", "rb").read() + (open(data + "/drilldyn.db-wal", "rb").read()
                                                   if os.path.exists(data + "/drilldyn.db-wal") else b"")
check("the database holds no key, only hashes", not any(k.split("_")[2].encode() in db
                                                       for k in (read_key, submit_key, admin_key)), "")
p = keys("list")
check("keys list shows ids and roles, never the keys",
      p.returncode == 0 and p.stdout.count(b"\n") >= 5 and b"read" in p.stdout and read_key.encode() not in p.stdout, p)

srv = Server(data_dir=data, workers=1,
             config="auth = on\ncors_origins = https://dash.example, https://other.example\njob_cost_max = 3\n").start()


def req(method, path, key=None, body=None, headers=None, header="Authorization"):
    h = dict(headers or {})
    if key:
        h[header] = ("Bearer " + key) if header == "Authorization" else key
    return srv.json(method, path, body, h)


# ---- 401 and 403 --------------------------------------------------------------------------
st, b, hd = req("GET", "/api/v1/jobs")
check("without a key the API is 401 unauthorized with the error shape", st == 401 and is_error(b, "unauthorized"), (st, b))
check("401 carries WWW-Authenticate: Bearer", hd.get("www-authenticate", "").startswith("Bearer"), hd)
st, b, _ = req("GET", "/api/v1/jobs", key="ddk_k000000000000_" + "0" * 48)
check("an unknown key is 401", st == 401 and is_error(b, "unauthorized"), (st, b))
st, b, _ = req("GET", "/api/v1/jobs", key="x" * 5000)
check("an overlong key is 401, not an error", st == 401 and is_error(b, "unauthorized"), (st, b))
st, b, _ = req("GET", "/api/v1/jobs", key=read_key)
check("a read key lists jobs (200)", st == 200 and "jobs" in b, (st, b))
st, b, _ = req("POST", "/api/v1/jobs", key=read_key, body=axial())
check("a read key cannot submit: 403 forbidden", st == 403 and is_error(b, "forbidden"), (st, b))
st, b, _ = req("POST", "/api/v1/batches", key=read_key, body={"jobs": [axial()]})
check("nor submit a batch: 403", st == 403 and is_error(b, "forbidden"), (st, b))
st, j, _ = req("POST", "/api/v1/jobs?wait=30", key=submit_key, body=axial())
check("a submit key submits (201)", st == 201 and j["status"] == "succeeded", (st, j))
st, j2, _ = req("GET", "/api/v1/jobs/" + j["id"], key=admin_key, header="X-API-Key")
check("an admin key reads, also via X-API-Key", st == 200 and j2["id"] == j["id"], (st, j2))
for path in ("/api/v1/health", "/api/v1/kinds", "/"):
    st, hd, _ = srv.request("GET", path)
    check("%s needs no key" % path, st in (200, 404) and st != 401, st)
# ---- admin endpoints: only the admin role manages keys --------------------------------------
st, b, _ = req("GET", "/api/v1/keys", key=submit_key)
check("a submit key cannot list keys: 403", st == 403 and is_error(b, "forbidden"), (st, b))
st, b, _ = req("GET", "/api/v1/keys", key=admin_key)
check("an admin key lists the keys, without the keys themselves",
      st == 200 and len(b["keys"]) == 5 and all("key" not in k and "hash" not in k for k in b["keys"])
      and submit_key not in json.dumps(b), (st, b))
st, nk, _ = req("POST", "/api/v1/keys", key=admin_key, body={"role": "read", "label": "made over HTTP"})
check("an admin key creates a key over HTTP (201), shown in that answer",
      st == 201 and nk["key"].startswith("ddk_" + nk["id"] + "_") and nk["role"] == "read", (st, nk))
st, b, _ = req("GET", "/api/v1/jobs?limit=1", key=nk["key"])
check("the new key works at once", st == 200, (st, b))
st, b, _ = req("POST", "/api/v1/keys", key=admin_key, body={"role": "root"})
check("a key with an unknown role is 422", st == 422, (st, b))
st, b, _ = req("DELETE", "/api/v1/keys/" + nk["id"], key=admin_key)
check("DELETE /api/v1/keys/{id} revokes it", st == 200 and b["revoked"] is True, (st, b))
st, b, _ = req("GET", "/api/v1/jobs?limit=1", key=nk["key"])
check("and it is refused from then on (401)", st == 401, (st, b))

p = keys("revoke", read_key.split("_")[1])
check("keys revoke exits 0", p.returncode == 0, p)
st, b, _ = req("GET", "/api/v1/jobs", key=read_key)
check("a revoked key is refused at once (401)", st == 401 and "revoked" in b["error"]["message"], (st, b))
p = keys("revoke", read_key.split("_")[1])
check("revoking it again says no such active key (exit 1)", p.returncode == 1, p)

# ---- rate limits and quotas -----------------------------------------------------------------
sts = [req("GET", "/api/v1/jobs?limit=1", key=slow_key)[0] for _ in range(4)]
check("a key with --rate 3 gets 3 requests, then 429", sts == [200, 200, 200, 429], sts)
st, b, hd = req("GET", "/api/v1/jobs?limit=1", key=slow_key)
check("429 says rate_limited with a Retry-After in seconds",
      st == 429 and is_error(b, "rate_limited") and int(hd.get("retry-after", "0")) >= 1, (st, b, hd))
st, _, _ = req("GET", "/api/v1/jobs?limit=1", key=submit_key)
check("other keys are not affected", st == 200, st)
half = heavy(71)
half["params"]["modes"] = 100  # about half heavy()'s cost estimate, under job_cost_max = 3
st, h1, _ = req("POST", "/api/v1/jobs", key=quota_key, body=half)
check("a key with --max-active 1 submits one job", st == 201, (st, h1))
st, b, hd = req("POST", "/api/v1/jobs", key=quota_key, body=axial(length_m="6.1 m"))
check("a second while the first is queued or running is 429 quota_exceeded with Retry-After",
      st == 429 and is_error(b, "quota_exceeded") and int(hd.get("retry-after", "0")) >= 1, (st, b, hd))
st, _, _ = req("DELETE", "/api/v1/jobs/" + h1["id"], key=quota_key)
st2, _, _ = req("POST", "/api/v1/jobs", key=quota_key, body=axial(length_m="6.1 m"))
check("once it is cancelled the key may submit again", st == 200 and st2 == 201, (st, st2))

# ---- the cost cap ----------------------------------------------------------------------------
st, b, _ = req("POST", "/api/v1/jobs", key=submit_key, body=heavy(72))
check("a job estimated above job_cost_max is 422 too_costly", st == 422 and is_error(b, "too_costly", "params"), (st, b))
st, b, _ = req("POST", "/api/v1/batches", key=submit_key, body={"jobs": [axial(), heavy(73)]})
check("and so is a batch holding one, naming the case", st == 422 and is_error(b, "too_costly", "jobs[1].params"), (st, b))

# ---- CORS ----------------------------------------------------------------------------------
st, hd, _ = srv.request("GET", "/api/v1/health", headers={"Origin": "https://dash.example"})
check("an allowed origin is echoed in Access-Control-Allow-Origin with Vary: Origin",
      hd.get("access-control-allow-origin") == "https://dash.example" and hd.get("vary") == "Origin", hd)
st, hd, _ = srv.request("GET", "/api/v1/health", headers={"Origin": "https://evil.example"})
check("another origin gets no CORS header", "access-control-allow-origin" not in hd, hd)
st, hd, _ = srv.request("OPTIONS", "/api/v1/jobs", headers={"Origin": "https://other.example",
                                                            "Access-Control-Request-Method": "POST"})
check("a preflight from an allowed origin is 204 with methods and headers",
      st == 204 and "POST" in hd.get("access-control-allow-methods", "")
      and "Authorization" in hd.get("access-control-allow-headers", ""), (st, hd))

# ---- security headers and static files ------------------------------------------------------
st, hd, _ = srv.request("GET", "/")
for name in ("content-security-policy", "x-content-type-options", "x-frame-options", "referrer-policy"):
    check("the dashboard carries %s" % name, name in hd, hd)
for path in ("/../etc/passwd", "/static/index.html", "/index.html/", "/app.js.bak", "/index.html%2e", "//etc/passwd", "/.git/config",
             "/drilldyn.db", "/var/drilldyn.db"):
    st, hd, body = srv.request("GET", path)
    check("GET %s is 404 (only the fixed file list is served)" % path, st == 404, st)

# ---- metrics --------------------------------------------------------------------------------
st, _, _ = srv.request("GET", "/metrics")
check("/metrics needs a key when auth is on", st == 401, st)
req("POST", "/api/v1/jobs", key=submit_key, body=axial())  # a cache hit
st, hd, body = srv.request("GET", "/metrics", headers={"Authorization": "Bearer " + submit_key})
text = body.decode()
check("/metrics is 200 in the Prometheus text format",
      st == 200 and hd.get("content-type", "").startswith("text/plain; version=0.0.4"), (st, hd))
for name in ('drilldyn_http_requests_total{code="401"}', 'drilldyn_http_requests_total{code="201"}',
             "drilldyn_http_request_duration_seconds_bucket{le=\"+Inf\"}", "drilldyn_queue_depth",
             'drilldyn_jobs{state="succeeded"}', "drilldyn_cache_hits_total", "drilldyn_workers_busy",
             "drilldyn_rate_limited_total"):
    check("/metrics has %s" % name, name in text, text[:300])
hits = [ln for ln in text.splitlines() if ln.startswith("drilldyn_cache_hits_total ")]
check("the cache hit was counted", hits and int(hits[0].split()[1]) >= 1, hits)
rc = srv.stop()
log = srv.log_text()
reqs = [ln for ln in log.splitlines() if " event=request " in ln]
check("one structured log line per request with method, path, status, ms",
      len(reqs) > 30 and all(" method=" in ln and " status=" in ln and " ms=" in ln for ln in reqs), (len(reqs), [ln for ln in reqs if " ms=" not in ln][:2]))
check("requests with a key log its id (never the key)",
      any(" key=" + submit_key.split("_")[1] in ln for ln in reqs) and submit_key not in log, "")
check("job lines log queued, running and the end", "status=queued" in log and "status=running" in log
      and "status=succeeded" in log, "")

# ---- auth defaults: off on loopback with a warning, on elsewhere --------------------------------
loop = Server(workers=1).start()
st, _, _ = loop.submit(axial())
check("on loopback with no config, keys are off (201 without a key)", st in (200, 201), st)
loop.stop()
check("and the server warns about it on stderr", "API keys are off" in loop.log_text(), "")
p = subprocess.Popen([BIN, "--listen", "0.0.0.0:0", "--data", tmp.name + "/wide", "--workers", "1"],
                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
line = b""
end = time.time() + 15
while not line.endswith(b"\n") and time.time() < end:
    r, _, _ = select.select([p.stdout], [], [], 0.2)
    if r:
        ch = os.read(p.stdout.fileno(), 1)
        if not ch:
            break
        line += ch
port = int(line.decode().strip().rsplit(":", 1)[1]) if line.startswith(b"listening on") else 0
try:
    urllib.request.urlopen("http://127.0.0.1:%d/api/v1/jobs" % port, timeout=10)
    code = 200
except urllib.error.HTTPError as e:
    code = e.code
except OSError as e:
    code = str(e)
check("listening on 0.0.0.0 turns keys on by default (401)", code == 401, code)
p.terminate()
p.wait(20)

# ---- backup and integrity -------------------------------------------------------------------
out = tmp.name + "/backup.db"
p = subprocess.run([BIN, "backup", "--data", data, out], capture_output=True, timeout=60)
check("drilldyn backup writes a checked copy", p.returncode == 0 and os.path.exists(out), p)
con = sqlite3.connect(out)
n = con.execute("SELECT count(*) FROM jobs").fetchone()[0]
ok = con.execute("PRAGMA integrity_check").fetchone()[0]
ver = con.execute("PRAGMA user_version").fetchone()[0]
con.close()
check("the backup holds the jobs, passes integrity_check and has the schema version",
      n >= 3 and ok == "ok" and ver >= 3, (n, ok, ver))
p = subprocess.run([BIN, "backup", "--data", data, out], capture_output=True, timeout=60)
check("backup refuses to overwrite an existing file", p.returncode == 1 and b"exists" in p.stderr, p)
p = subprocess.run([BIN, "check", "--data", data], capture_output=True, timeout=60)
check("drilldyn check says ok", p.returncode == 0 and p.stdout.strip() == b"ok", p)

# ---- the config example documents every option and loads ---------------------------------------
root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
example = os.path.join(root, "deploy", "drilldyn.conf.example")
text = open(example).read()
src = open(os.path.join(root, "server", "config.c")).read()
import re  # noqa: E402
opts = set(re.findall(r'INT_OPT\("([a-z_]+)"', src) + re.findall(r'SIZE_OPT\("([a-z_]+)"', src)
           + re.findall(r'strcmp\(key, "([a-z_]+)"\) == 0', src))
missing = [o for o in sorted(opts - {"config"}) if not re.search(r"^#? ?%s = " % o, text, re.M)]
check("every config option (%d) is documented in deploy/drilldyn.conf.example" % len(opts),
      len(opts) >= 18 and not missing, missing)
ex = Server(data_dir=tmp.name + "/example", extra=["--config", example, "--listen", "127.0.0.1:0",
                                                   "--data", tmp.name + "/example"])
try:
    ex.start()
    started = True
except RuntimeError as e:
    started = str(e)
check("the example config loads (with --listen and --data on the command line)", started is True, started)
if started is True:
    st, _, _ = ex.json("GET", "/api/v1/jobs")
    check("its auth = auto on loopback leaves keys off", st == 200, st)
    ex.stop()

# ---- upgrades: a schema-1 database is migrated, a newer one refused ----------------------------------
old = tmp.name + "/old"
os.makedirs(old)
con = sqlite3.connect(old + "/drilldyn.db")
# the schema as release 1 created it (server/store_sqlite.c migration 1), with one finished job
con.executescript("""
CREATE TABLE jobs (seq INTEGER PRIMARY KEY, id TEXT NOT NULL UNIQUE, kind TEXT NOT NULL,
 cache_key TEXT NOT NULL, canonical TEXT NOT NULL, label TEXT, status TEXT NOT NULL,
 progress REAL NOT NULL DEFAULT 0, attempts INTEGER NOT NULL DEFAULT 0, created_at INTEGER NOT NULL,
 started_at INTEGER, finished_at INTEGER, lease_owner TEXT, lease_expires INTEGER, error_code TEXT,
 error_message TEXT);
CREATE INDEX jobs_status ON jobs(status, seq);
CREATE INDEX jobs_kind ON jobs(kind, seq);
CREATE INDEX jobs_cache ON jobs(cache_key, seq);
CREATE UNIQUE INDEX jobs_cache_live ON jobs(cache_key) WHERE status IN ('queued','running','succeeded');
CREATE TABLE results (job_id TEXT PRIMARY KEY REFERENCES jobs(id), body TEXT NOT NULL);
INSERT INTO jobs (id, kind, cache_key, canonical, status, progress, attempts, created_at, started_at, finished_at)
 VALUES ('jold0000000000000000000001', 'modal.axial', 'k1', '{}', 'succeeded', 1, 1, 1700000000000,
         1700000000100, 1700000000200);
INSERT INTO results VALUES ('jold0000000000000000000001', '{"modes":[{"index":1,"frequency_hz":1.25}]}');
PRAGMA user_version = 1;
""")
con.commit()
con.close()
up = Server(data_dir=old, workers=1).start()
st, j, _ = up.json("GET", "/api/v1/jobs/jold0000000000000000000001")
check("a schema-1 database is migrated in place and its jobs are kept", st == 200 and j["status"] == "succeeded", (st, j))
st, b, _ = up.json("POST", "/api/v1/batches", {"jobs": [axial()]})
check("the migrated database takes batches", st == 201, (st, b))
up.stop()
con = sqlite3.connect(old + "/drilldyn.db")
ver = con.execute("PRAGMA user_version").fetchone()[0]
con.execute("PRAGMA user_version = 99")
con.commit()
con.close()
check("user_version is the current schema after the upgrade", ver == 5, ver)  # 5: owners, budgets, prune_set
p = subprocess.run([BIN, "--listen", "127.0.0.1:0", "--data", old], capture_output=True, timeout=20)
check("a database newer than the server is refused with a message (no downgrade)",
      p.returncode != 0 and b"newer than this server" in p.stderr, (p.returncode, p.stderr))
done()
