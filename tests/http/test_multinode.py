"""tests/http/test_multinode.py: three drilldyn nodes on one shared PostgreSQL store (DESIGN
4.1 --store): a throw-away cluster of the test's own (tests/pg_cluster.py), a 300-case batch
submitted to node A, node B killed with SIGKILL while it runs jobs, every result fetched from
node C. Checks that every case ended once as succeeded (B's jobs taken over after their
leases expired), that the same request sent to C answers cached, that a log uploaded on A
feeds a job submitted on C (no shared disk: each node has its own --data), that a ?wait on
C wakes when another node finishes, and that drilldyn check passes on the store.
Without PostgreSQL on the machine it prints a loud SKIP (stdout and stderr) and passes."""
import os
import signal
import subprocess
import sys
import time

sys.dont_write_bytecode = True
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, ".."))
import pg_cluster  # noqa: E402
from drilldyn_http import BIN, SLOW, Server, axial, check, done  # noqa: E402
from test_whirlid_http import BACK, G, R1, accel_rows, csv_text  # noqa: E402


def long_job():
    """A torsional.stick_slip job of several seconds at least (300 s simulated, tolerance 1e-3)."""
    return {"kind": "torsional.stick_slip",
            "model": {"material": {"shear_modulus": "79.3 GPa", "density": "7850 kg/m3"},
                      "sections": [{"length": "1530.7 m", "outer_diameter": "5 in",
                                    "inner_diameter": "4.276 in"}],
                      "mud": {"density": "1240 kg/m3"},
                      "well": {"survey": [{"md": "0 m", "inclination": "37.3 deg"}]}},
            "params": {"friction": {"static": 0.31, "dynamic": 0.217},
                       "top_drive": {"inertia": "2900 kg*m2", "rpm": "60 rpm", "ramp": "1 s",
                                     "controller": {"type": "pi", "kp": "38000 N*m*s/rad",
                                                    "ki": "100000 N*m/rad"}},
                       "duration": "300 s", "tolerance": 0.001}}

N_CASES = 300
# The lease of a running job (server/limits.h SRV_LEASE_S) plus a sweep period
# (SRV_SWEEP_S): after this a dead node's jobs are back in the queue.
LEASE_S, SWEEP_S = 30, 5
WAIT = 60  # the longest ?wait the API takes (s)

if pg_cluster.find_bin() is None:
    msg = pg_cluster.skip_message()
    print("ok - multi-node test # " + msg, flush=True)
    sys.stderr.write("\n*** %s ***\n\n" % msg)
    sys.exit(0)

pg = pg_cluster.PgCluster().start()
try:
    nodes = {}
    for name in "ABC":
        nodes[name] = Server(workers=1, extra=["--store", pg.url]).start()
    A, B, C = nodes["A"], nodes["B"], nodes["C"]
    check("three nodes start on one PostgreSQL store", all(n.port for n in nodes.values()))
    check("each logs the shared store", all("store=postgresql" in n.log_text() for n in nodes.values()))

    # ---- an upload on A feeds a job on C ----------------------------------------------------
    rows = accel_rows(BACK["rpm"], BACK["whirl_hz"], BACK["radius_m"], R1, 1000.0, 4000, noise=0.3, seed=5)
    text = csv_text(["time", "ax1", "ax2", "ay"], [(t, a / G, b / G, c / G) for t, a, b, c in rows])
    st, up, _ = A.json("POST", "/api/v1/uploads", text, {"Content-Type": "text/csv"})
    check("an accelerometer log uploads to node A (201)", st == 201 and up and len(up["id"]) == 64, (st, up))
    check("C's data directory does not have it", not os.path.exists(os.path.join(C.data_dir, "uploads", up["id"])))
    params = {"upload": up["id"], "method": "accelerometers",
              "channels": {"time": "time", "ax1": "ax1", "ax2": "ax2", "ay": "ay",
                           "units": {"ax1": "g", "ax2": "g", "ay": "g"}},
              "accelerometer_radius": "3.5 in", "lowpass": "50 Hz"}
    t0 = time.time()
    st, j, _ = C.submit({"kind": "identify.whirl", "params": params}, wait=WAIT)
    check("the identify.whirl job naming A's upload is accepted by node C (201)", st == 201 and j, (st, j))
    if st == 201 and j["status"] != "succeeded":
        j = C.wait_job(j["id"], timeout=60)
    check("and succeeds (on whichever node claimed it)", j and j["status"] == "succeeded", j)
    st, r, _ = C.json("GET", "/api/v1/jobs/%s/result" % j["id"]) if j and "id" in j else (0, None, None)
    want = BACK["whirl_hz"]
    # 2 %: the tolerance of test_whirlid_http.py for the same log (eq. 7.11's phase slope)
    check("its whirl speed is the log's %.3f Hz within 2 %%" % want,
          st == 200 and r and abs(r["whirl_speed_hz"] - want) / abs(want) < 0.02, (st, r and r.get("whirl_speed_hz")))

    # ---- the 300-case batch on A, B killed mid-run ---------------------------------------------
    # every 50th case is a heavy one (about a second): the pool runs a light case in a few
    # ms, so without them the moment B holds a running job is too short to catch reliably
    from drilldyn_http import heavy  # noqa: E402
    reqs = [heavy(100 + i) if i % 50 == 25 else axial(length_m="%.4f m" % (4.0 + 0.0137 * i))
            for i in range(N_CASES)]
    st, b, _ = A.json("POST", "/api/v1/batches", {"jobs": reqs, "label": "multinode"})
    check("a %d-case batch is accepted by node A (201)" % N_CASES,
          st == 201 and b and b["total"] == N_CASES and b["cached"] == 0, (st, b and b.get("cached")))
    bid = b["id"] if st == 201 else ""
    kids = B.wait_children(timeout=60)
    b_pid = B.proc.pid
    # B's lease owner is host:pid:random (server/main.c); its running jobs at the kill
    running_b = 0

    # the heavy cases' job ids: B is killed while it runs one of them, because a light case
    # (a few ms) can be finished and committed between the check and the kill
    st, listing, _ = A.json("GET", "/api/v1/batches/" + bid) if bid else (0, None, None)
    heavy_ids = [c["id"] for i, c in enumerate((listing or {}).get("jobs", [])) if i % 50 == 25]
    check("the batch lists its %d cases, heavy ones included" % N_CASES,
          st == 200 and len(listing["jobs"]) == N_CASES and heavy_ids, (st, heavy_ids))

    def b_running(only_heavy=False):
        among = " AND id IN (%s)" % ",".join("'%s'" % i for i in heavy_ids) if only_heavy else ""
        return int(pg.psql("SELECT count(*) FROM jobs WHERE status = 'running' AND "
                           "lease_owner LIKE '%%:%d:%%'%s" % (b_pid, among)))
    # A and C are held (SIGSTOP) until B runs a heavy case, so B surely holds a lease at its
    # kill however fast the other nodes drain the batch; they go on (SIGCONT) right after it
    for n in (A, C):
        os.kill(n.proc.pid, signal.SIGSTOP)
    end = time.time() + 60 * SLOW
    while kids and heavy_ids and time.time() < end and b_running(True) < 1:
        time.sleep(0.01)
    waited = time.time() - (end - 60 * SLOW)
    if kids:
        B.kill9()
        running_b = b_running()
    by_owner = pg.psql("SELECT status, split_part(coalesce(lease_owner, '-'), ':', 2), count(*) "
                       "FROM jobs GROUP BY 1, 2 ORDER BY 1, 2").replace("\n", "; ")
    for n in (A, C):
        os.kill(n.proc.pid, signal.SIGCONT)
    check("node B is killed (SIGKILL) while it runs a job", kids and running_b >= 1,
          (kids, running_b, "B pid %d, waited %.2f s" % (b_pid, waited), by_owner))
    lost_ids = pg.psql("SELECT id FROM jobs WHERE status = 'running' AND lease_owner LIKE '%%:%d:%%'"
                       % b_pid).split()

    # every result, fetched from C
    end = time.time() + (LEASE_S + SWEEP_S + 90) * SLOW
    fin = None
    while time.time() < end:
        st, fin, _ = C.json("GET", "/api/v1/batches/" + bid)
        if st == 200 and fin["status"] in ("succeeded", "failed", "cancelled"):
            break
        time.sleep(0.5)
    check("node C sees the batch end succeeded", fin and fin["status"] == "succeeded" and
          fin["counts"]["succeeded"] == N_CASES, fin and (fin["status"], fin["counts"]))
    ok_results = 0
    for case in (fin or {}).get("jobs", []):
        st, res, _ = C.json("GET", "/api/v1/jobs/%s/result" % case["id"])
        ok_results += st == 200 and isinstance(res, dict) and len(res.get("modes", [])) > 0
    check("node C serves all %d results" % N_CASES, ok_results == N_CASES, ok_results)
    row = pg.psql("SELECT count(*), count(DISTINCT cache_key), sum(CASE WHEN status = 'succeeded' "
                  "THEN 1 ELSE 0 END), (SELECT count(*) FROM results r JOIN batch_jobs bj ON "
                  "bj.job_id = r.job_id) FROM jobs j WHERE j.id IN (SELECT job_id FROM batch_jobs)")
    n, keys, ok, results = (int(x) for x in row.split("|"))
    check("every case is one job, ended once as succeeded with one result (%s)" % row,
          n == N_CASES and keys == N_CASES and ok == N_CASES and results == N_CASES, row)
    if lost_ids:
        att = pg.psql("SELECT min(attempts), max(attempts), min(status), max(status) FROM jobs "
                      "WHERE id IN (%s)" % ",".join("'%s'" % i for i in lost_ids))
        check("the jobs B was running were taken over by another node and succeeded (%s)" % att,
              att.endswith("succeeded|succeeded") and att.startswith("2|2"), att)
    leased = pg.psql("SELECT count(*) FROM jobs WHERE lease_owner IS NOT NULL")
    check("no job is left leased", leased == "0", leased)

    # ---- the same request on C: cached ---------------------------------------------------------
    st, same, _ = C.submit(reqs[7])
    check("the same request sent to node C answers cached (200, the batch's job)",
          st == 200 and same and same["cached"] is True and same["status"] == "succeeded" and
          same["id"] == fin["jobs"][7]["id"], (st, same))

    # ---- a ?wait on one node wakes when another node's worker finishes ------------------------
    # B is dead, C serves, A serves. A long job keeps one node's only worker busy; a light
    # job sent with ?wait to that busy node can only run on the other one, so the waiting
    # connection can only be woken by the store's notification (LISTEN/NOTIFY).
    st, hj, _ = A.submit(long_job())
    busy = None
    end = time.time() + 30 * SLOW
    while busy is None and st == 201 and time.time() < end:
        owner = pg.psql("SELECT coalesce(lease_owner, '') FROM jobs WHERE id = '%s' AND "
                        "status = 'running'" % hj["id"])
        for n in (A, C):
            if (":%d:" % n.proc.pid) in owner:
                busy = n
        time.sleep(0.02)
    check("a long job runs on one of the live nodes", busy is not None and st == 201, (st, hj))
    if busy is not None:
        idle = C if busy is A else A
        t0 = time.time()
        st, w, _ = busy.submit(axial(length_m="9.876 m"), wait=WAIT)
        took = time.time() - t0
        heavy_state = pg.psql("SELECT status FROM jobs WHERE id = '%s'" % hj["id"])
        ran_idle = w and ("id=%s kind=modal.axial status=succeeded" % w["id"]) in idle.log_text()
        check("a ?wait on the busy node answers when the other node finishes the job "
              "(%.2f s, the long job still %s)" % (took, heavy_state),
              st == 201 and w and w["status"] == "succeeded" and heavy_state == "running" and ran_idle,
              (st, w, heavy_state, ran_idle))
        # a cancel on the idle node stops the busy node's worker at once (its listener hears
        # the store's notification), not at the next lease renewal (SRV_LEASE_S / 3)
        t0 = time.time()
        st, _, _ = idle.json("DELETE", "/api/v1/jobs/" + hj["id"])
        mark = "id=%s kind=torsional.stick_slip status=cancelled" % hj["id"]
        while time.time() - t0 < 10 * SLOW and mark not in busy.log_text():
            time.sleep(0.02)
        took = time.time() - t0
        check("a cancel sent to the other node stops the running worker in %.2f s (< 2 s)" % took,
              st == 200 and mark in busy.log_text() and took < 2 * SLOW, (st, took))

    # ---- the database unreachable: 503 with Retry-After, no crash, reconnection -----------------
    pg.halt()
    st, body, hd = A.json("GET", "/api/v1/jobs")
    check("with the database down a request is 503 with Retry-After",
          st == 503 and hd.get("retry-after") and body and body.get("error", {}).get("code") == "store_unavailable",
          (st, body, hd.get("retry-after")))
    st, body, hd = A.json("POST", "/api/v1/jobs", axial(length_m="8.765 m"))
    check("and a submission too (nothing is accepted that is not stored)", st == 503 and hd.get("retry-after"), (st, body))
    time.sleep(1.5)
    check("the node is still running", A.proc.poll() is None and C.proc.poll() is None)
    pg.resume()
    ok = False
    end = time.time() + 20 * SLOW
    while not ok and time.time() < end:
        st, w, _ = A.submit(axial(length_m="8.765 m"), wait=WAIT)
        ok = st == 201 and w and w["status"] == "succeeded"
        if not ok:
            time.sleep(0.5)
    check("once the database is back the node reconnects and runs jobs", ok, (st, w))

    # ---- drilldyn check on the shared store -----------------------------------------------------
    r = subprocess.run([BIN, "check", "--store", pg.url], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    check("drilldyn check --store passes (ok)", r.returncode == 0 and r.stdout.strip() == b"ok",
          (r.returncode, r.stdout, r.stderr))
    A.stop()
    C.stop()
finally:
    pg.stop()
done()
