"""tests/http/test_retention.py: the retention policy (issue 19) against the real binary and
the test's own database: `drilldyn prune --dry-run` names and keeps, `drilldyn prune` removes
finished jobs older than retain_days with their results, the batches whose jobs all went and
the old uploads no remaining job names, never a queued job; retain_max_bytes takes the
oldest finished jobs; the SQLite file gives its pages back; the server prunes at start and
counts it in /metrics. Jobs are aged by moving their finished_at back in the database (and
upload files by their mtime), with the server stopped."""
import os
import re
import sqlite3
import subprocess
import sys
import time

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import BIN, Server, axial, heavy, check, done  # noqa: E402

DAY_MS = 86400000
srv = Server(workers=1, config="drain = 0\n").start()
data = srv.data_dir
uploads = os.path.join(data, "uploads")
old_ids = []
for i in range(4):
    st, j, _ = srv.submit(axial(20.0 + i), wait=60)
    check("job %d succeeds" % i, st == 201 and j["status"] == "succeeded", (st, j))
    old_ids.append(j["id"])
st, b, _ = srv.json("POST", "/api/v1/batches", {"jobs": [axial(30.0), axial(31.0)]})
check("a batch of two", st == 201, (st, b))
batch_jobs = [it["id"] for it in b["jobs"]]
for jid in batch_jobs:
    srv.wait_job(jid, timeout=120)
st, keep, _ = srv.submit(axial(40.0), wait=60)
check("a recent job", st == 201 and keep["status"] == "succeeded", (st, keep))
CSV = "time,hookload,disp\n" + "".join("%.3f,%d,%d\n" % (i * 0.001, 1000 + i, i) for i in range(100))
st, u_old, _ = srv.json("POST", "/api/v1/uploads", CSV, {"Content-Type": "text/csv"})
st2, u_used, _ = srv.json("POST", "/api/v1/uploads", CSV + "0.100,1100,100\n", {"Content-Type": "text/csv"})
check("two uploads", st == 201 and st2 == 201, (st, st2))
model = axial()["model"]
model["components"] = [{"type": "sensor", "name": "surface", "at": "10 m"}]
st, uj, _ = srv.submit({"kind": "identify.surface", "model": model,
                        "params": {"upload": u_used["id"], "sensor": "surface", "field": "axial",
                                   "channels": {"time": "time", "force": "hookload", "displacement": "disp"}}})
check("a recent job names the second upload", st == 201, (st, uj))
srv.wait_job(uj["id"], timeout=120)
# a job still queued when the server stops (drain = 0 hands the running one back)
st, q1, _ = srv.submit(heavy(1))
st, q2, _ = srv.submit(heavy(2))
srv.stop()

db_path = os.path.join(data, "drilldyn.db")
con = sqlite3.connect(db_path)
aged = old_ids + batch_jobs
con.execute("UPDATE jobs SET finished_at = finished_at - 3 * %d WHERE id IN (%s)" %
            (DAY_MS, ",".join("?" * len(aged))), aged)
con.commit()
states = dict(con.execute("SELECT id, status FROM jobs WHERE id IN (?, ?)", (q1["id"], q2["id"])).fetchall())
con.close()
check("the heavy jobs are queued (or were left running) in the stopped server's database",
      all(s in ("queued", "running") for s in states.values()) and len(states) == 2, states)
three_days_ago = time.time() - 3 * 86400
for u in (u_old, u_used):
    os.utime(os.path.join(uploads, u["id"]), (three_days_ago, three_days_ago))


def count(sql, args=()):
    c = sqlite3.connect(db_path)
    try:
        return c.execute(sql, args).fetchone()[0]
    finally:
        c.close()


def prune(*args):
    return subprocess.run([BIN, "prune", "--data", data] + list(args), capture_output=True, timeout=120)


n_jobs, n_results = count("SELECT count(*) FROM jobs"), count("SELECT count(*) FROM results")
p = prune("--retain-days", "2", "--dry-run")
out = p.stdout.decode()
check("prune --dry-run exits 0", p.returncode == 0, p)
check("it names every aged job and the batch", all("would remove job " + j in out for j in aged) and
      "would remove batch " + b["id"] in out, out)
check("and the old unused upload, not the one a job names",
      "would remove upload " + u_old["id"] in out and u_used["id"] not in out, out)
check("and never the recent or the queued jobs", keep["id"] not in out and q1["id"] not in out and q2["id"] not in out, out)
check("a dry run removes nothing", count("SELECT count(*) FROM jobs") == n_jobs and
      os.path.exists(os.path.join(uploads, u_old["id"])), out)

pages_before = count("PRAGMA page_count")
p = prune("--retain-days", "2")
out = p.stdout.decode()
check("prune removes and prints what it removed", p.returncode == 0 and all("removed job " + j in out for j in aged) and
      re.search(r"^removed %d " % (len(aged) + 2), out, re.M), out)
check("the aged jobs and their results are gone from the database",
      count("SELECT count(*) FROM jobs") == n_jobs - len(aged) and
      count("SELECT count(*) FROM results") == n_results - len(aged), (n_jobs, n_results))
check("the batch whose jobs all went is gone", count("SELECT count(*) FROM batches WHERE id = ?", (b["id"],)) == 0)
check("the recent job, the job naming the upload and the queued jobs stay",
      count("SELECT count(*) FROM jobs WHERE id IN (?, ?, ?, ?)", (keep["id"], uj["id"], q1["id"], q2["id"])) == 4)
check("the old unused upload's file is gone, the named one stays",
      not os.path.exists(os.path.join(uploads, u_old["id"])) and os.path.exists(os.path.join(uploads, u_used["id"])),
      os.listdir(uploads))
check("the SQLite file gives its freed pages back (auto_vacuum incremental, freelist empty)",
      count("PRAGMA auto_vacuum") == 2 and count("PRAGMA freelist_count") == 0 and
      count("PRAGMA page_count") <= pages_before, (pages_before, count("PRAGMA page_count")))
p = prune("--retain-days", "2")
check("a second prune finds nothing", p.returncode == 0 and "removed 0 " in p.stdout.decode(), p.stdout)

# ---- retain_max_bytes: the oldest finished jobs go until under, never a queued one ----------
p = prune("--retain-max-bytes", "1")
out = p.stdout.decode()
check("over retain_max_bytes the finished jobs go, oldest first", p.returncode == 0 and "removed job " + keep["id"] in out,
      out)
check("but never a queued job", count("SELECT count(*) FROM jobs WHERE id IN (?, ?)", (q1["id"], q2["id"])) == 2)

# ---- the server prunes at start, and counts it in /metrics ---------------------------------
srv2 = Server(data_dir=data, workers=1, config="retain_days = 2\njob_time_limit = 120\n").start()
st, j, _ = srv2.submit(axial(50.0), wait=60)
srv2.stop()
con = sqlite3.connect(db_path)
con.execute("UPDATE jobs SET finished_at = finished_at - 3 * %d WHERE id = ?" % DAY_MS, (j["id"],))
con.commit()
con.close()
srv3 = Server(data_dir=data, workers=1, config="retain_days = 2\n").start()
gone = False
for _ in range(100):
    st, _, _ = srv3.json("GET", "/api/v1/jobs/" + j["id"])
    if st == 404:
        gone = True
        break
    time.sleep(0.1)
check("the server prunes at start: the aged job is gone (404)", gone, st)
st, hd, body = srv3.request("GET", "/metrics")
m = re.search(r'^drilldyn_pruned_total\{what="job"\} (\d+)', body.decode(), re.M)
check("/metrics counts the pruned jobs", st == 200 and m and int(m.group(1)) >= 1, body[-600:])
check("and has the store size gauge", b"drilldyn_store_bytes " in body)
check("the prune is logged", "event=prune" in srv3.log_text() or "prune jobs=" in srv3.log_text(), srv3.log_text()[-1500:])
srv3.stop()
done()
