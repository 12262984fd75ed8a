"""tests/http/test_restart.py: durability and worker isolation against the live server:
jobs and results survive a restart; kill -9 with jobs queued and running loses none; SIGTERM
drains and exits 0; one server per data directory; a crashing worker is retried once then
failed with the reason; a job past its time limit likewise."""
import os
import signal
import sqlite3
import subprocess
import sys
import tempfile
import threading
import time

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import BIN, Server, axial, heavy, check, done  # noqa: E402

tmp = tempfile.TemporaryDirectory(prefix="drilldyn-restart-")
data = tmp.name + "/data"


def alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:
        with open("/proc/%d/stat" % pid) as f:
            return f.read().split(") ", 1)[1][0] != "Z"
    except OSError:
        return False


def wait_until(pred, timeout):
    end = time.time() + timeout
    while time.time() < end:
        v = pred()
        if v:
            return v
        time.sleep(0.05)
    return None


# ---- a finished job and its result, then kill -9 with jobs queued and one running ---------
a = Server(data_dir=data, workers=1).start()
st, done_job, _ = a.submit(axial(), wait=30)
check("a job succeeds before the crash", st == 201 and done_job["status"] == "succeeded", done_job)
_, _, result_before = a.request("GET", done_job["links"]["result"])
heavy_ids = []
for tag in range(10, 14):
    st, j, _ = a.submit(heavy(tag))
    heavy_ids.append(j["id"])
check("four heavy jobs are accepted", len(set(heavy_ids)) == 4, heavy_ids)
running = a.wait_job(heavy_ids[0], states=("running",), timeout=30)
check("the first heavy job is running", running and running["status"] == "running", running)
kids = wait_until(a.children, 10) or []
check("its worker is a child process of the server", len(kids) == 1, kids)
a.kill9()
gone = wait_until(lambda: not any(alive(k) for k in kids), 5)
check("kill -9 of the server takes its worker children down (PR_SET_PDEATHSIG)", gone, kids)

b = Server(data_dir=data, workers=1).start()
check("the server restarts on the same data directory after kill -9", b.port > 0)
st, j, _ = b.json("GET", done_job["links"]["self"])
check("the finished job survived", st == 200 and j["status"] == "succeeded", j)
_, _, result_after = b.request("GET", done_job["links"]["result"])
check("its result survived byte for byte", result_after == result_before and len(result_before) > 100,
      (len(result_before), len(result_after)))
final = [b.wait_job(i, timeout=40) for i in heavy_ids]
check("after the restart every accepted job ends succeeded",
      all(f and f["status"] == "succeeded" for f in final), [f and f["status"] for f in final])
check("the job killed mid-run did not lose an attempt to the crash of the server",
      all(f and f.get("attempts") == 1 for f in final), [f and f.get("attempts") for f in final])
st, j, _ = b.submit(axial())
check("the cache survives the restart (200, cached)", st == 200 and j["cached"] and j["id"] == done_job["id"], (st, j))

# ---- one server per data directory -----------------------------------------------------------
p = subprocess.run([BIN, "--listen", "127.0.0.1:0", "--data", data], capture_output=True, timeout=20)
check("a second server on the same data directory refuses to start",
      p.returncode != 0 and b"another drilldyn server" in p.stderr and b"listening" not in p.stdout,
      (p.returncode, p.stderr[-300:]))

# ---- the database: WAL, versioned schema, durable rows ---------------------------------------
db = sqlite3.connect("file:%s/drilldyn.db?mode=ro" % data, uri=True)
check("the database is in WAL mode", db.execute("PRAGMA journal_mode").fetchone()[0] == "wal")
check("the schema is versioned (user_version >= 1)", db.execute("PRAGMA user_version").fetchone()[0] >= 1)
n = db.execute("SELECT count(*) FROM jobs").fetchone()[0]
check("every accepted job is a row", n == 5, n)
r = db.execute("SELECT count(*) FROM results").fetchone()[0]
check("every succeeded job has a stored result", r == 5, r)
db.close()

# ---- SIGTERM drains: the running job finishes, the queued one stays queued -------------------
st, j1, _ = b.submit(heavy(20))
st, j2, _ = b.submit(heavy(21))
b.wait_job(j1["id"], states=("running",), timeout=30)
t = time.time()
rc = b.stop(signal.SIGTERM, timeout=30)
check("SIGTERM exits with status 0", rc == 0, rc)
check("SIGTERM waits for the running job (well within the 10 s drain)", time.time() - t < 12, time.time() - t)
c = Server(data_dir=data, workers=1, config="drain = 0\njob_time_limit = 60\n").start()
st, x1, _ = c.json("GET", "/api/v1/jobs/" + j1["id"])
check("the job running at SIGTERM was finished before exit", x1["status"] == "succeeded", x1)
st, x2, _ = c.json("GET", "/api/v1/jobs/" + j2["id"])
check("the queued job was left queued (or is already picked up again)", x2["status"] in ("queued", "running", "succeeded"), x2)
x2 = c.wait_job(j2["id"], timeout=30)
check("and it succeeds after the restart", x2["status"] == "succeeded", x2)

# ---- drain = 0: SIGTERM returns the running job to the queue ----------------------------------
st, j3, _ = c.submit(heavy(22))
c.wait_job(j3["id"], states=("running",), timeout=30)
waited = []
th = threading.Thread(target=lambda: waited.append(c.json("GET", "/api/v1/jobs/" + j3["id"] + "?wait=60")))
th.start()
time.sleep(0.3)
t = time.time()
rc = c.stop(signal.SIGTERM, timeout=30)
th.join(10)
check("SIGTERM with drain = 0 exits 0 at once", rc == 0 and time.time() - t < 5, (rc, time.time() - t))
check("a connection waiting on a job is answered before the server exits",
      waited and waited[0][0] == 200 and waited[0][1]["id"] == j3["id"], waited)
db = sqlite3.connect("file:%s/drilldyn.db?mode=ro" % data, uri=True)
row = db.execute("SELECT status, attempts, lease_owner FROM jobs WHERE id = ?", (j3["id"],)).fetchone()
db.close()
check("the running job went back to the queue, its lease released and its attempt not counted",
      row == ("queued", 0, None), row)

# ---- crashes: retried once, then failed with the reason ----------------------------------------
d = Server(data_dir=data, workers=1, config="job_time_limit = 60\n").start()
x3 = d.wait_job(j3["id"], timeout=30)
check("the returned job succeeds on the next start", x3["status"] == "succeeded", x3)
st, victim, _ = d.submit(heavy(30))
for attempt in (1, 2):
    # running in the store comes just before the fork: wait for the child as well
    j = wait_until(lambda: (lambda s: s if s["status"] == "running" and s["attempts"] == attempt
                            and d.children() else None)(
        d.json("GET", "/api/v1/jobs/" + victim["id"])[1]), 30)
    kids = d.children()
    check("attempt %d is running in a child" % attempt, j and len(kids) == 1, (j, kids))
    for k in kids:
        os.kill(k, signal.SIGSEGV)
    if attempt == 1:
        time.sleep(0.3)
        st, h, _ = d.json("GET", "/api/v1/health")
        check("the server survives a crashing worker", st == 200 and h["status"] == "ok", st)
f = d.wait_job(victim["id"], timeout=30)
check("a job whose worker crashes twice fails", f["status"] == "failed" and f["attempts"] == 2, f)
check("with the reason 'worker crashed (signal 11)'",
      f.get("error", {}).get("message") == "worker crashed (signal 11)", f.get("error"))
st, body, _ = d.json("GET", f["links"]["result"])
check("a failed job has no result (409)", st == 409, st)
st, ok, _ = d.submit(axial("6.125 m"), wait=30)
check("the next job runs normally", ok["status"] == "succeeded", ok)
check("the log names the retry", "retry=1 reason=\"worker crashed (signal 11)\"" in d.log_text())
d.stop()

# ---- the time limit -------------------------------------------------------------------------
e = Server(data_dir=data, workers=1, config="job_time_limit = 1\n").start()
st, slow, _ = e.submit(heavy(40))
f = e.wait_job(slow["id"], timeout=40)
check("a job past its 1 s time limit fails at once, not retried (it would use its limit again)",
      f["status"] == "failed" and f["attempts"] == 1 and f.get("error", {}).get("code") == "timeout", f)
check("with the reason 'job exceeded its time limit of 1 s'",
      f.get("error", {}).get("message") == "job exceeded its time limit of 1 s", f.get("error"))
check("the time-limited job left no worker behind", wait_until(lambda: not e.children(), 5), e.children())
# ---- expired leases of another node: the periodic sweep re-queues or fails them -----------
db = sqlite3.connect("%s/drilldyn.db" % data, timeout=10)
now_ms = int(time.time() * 1000)
with db:
    for ghost, attempts in (("jghost0000000000000000001", 1), ("jghost0000000000000000002", 2)):
        db.execute("INSERT INTO jobs (id, kind, cache_key, canonical, label, status, progress, attempts,"
                   " created_at, started_at, lease_owner, lease_expires)"
                   " SELECT ?, kind, ?, canonical, NULL, 'running', 0.5, ?, ?, ?, 'ghost-node:1:0', ?"
                   " FROM jobs WHERE id = ?",
                   (ghost, "ghost-key-%d" % attempts, attempts, now_ms, now_ms, now_ms - 1000, done_job["id"]))
db.close()
g1 = e.wait_job("jghost0000000000000000001", timeout=20)
check("a running job whose lease expired on another node is re-queued and run here",
      g1 and g1["status"] == "succeeded" and g1["attempts"] == 2, g1)
g2 = e.wait_job("jghost0000000000000000002", timeout=20)
check("one that already had its last attempt fails with the reason",
      g2 and g2["status"] == "failed" and "lost" in g2.get("error", {}).get("message", ""), g2)
rc = e.stop()
check("the last server stops with 0", rc == 0, rc)
done()
