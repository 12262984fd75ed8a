"""bench/bench_nodes.py BUILD: the store's figures in make bench: claims+commits per second
of each backend (bench_store), and jobs per second of 1, 2 and 3 drilldyn nodes (one
worker each) sharing a throw-away PostgreSQL cluster, next to one node on SQLite. On a
2-core machine the nodes share the CPUs: the figure is the store's overhead, not scaling."""
import os
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests"))
sys.path.insert(0, os.path.join(HERE, "..", "tests", "http"))
sys.dont_write_bytecode = True
import pg_cluster  # noqa: E402
import drilldyn_http  # noqa: E402
from drilldyn_http import Server, axial  # noqa: E402

drilldyn_http.check = lambda *a, **k: True  # the servers' own stop checks: not bench output

build = sys.argv[1] if len(sys.argv) > 1 else "build"
N_JOBS = 100


def jobs_per_s(nodes, tag):
    reqs = [axial(length_m="%.5f m" % (3.0 + 0.00731 * i + tag)) for i in range(N_JOBS)]
    t0 = time.time()
    st, b, _ = nodes[0].json("POST", "/api/v1/batches", {"jobs": reqs})
    if st != 201:
        return float("nan")
    while True:
        st, b, _ = nodes[-1].json("GET", "/api/v1/batches/" + b["id"])
        if b["status"] in ("succeeded", "failed", "cancelled"):
            break
        time.sleep(0.05)
    return N_JOBS / (time.time() - t0)


exe = os.path.join(build, "bench", "bench_store")
with tempfile.TemporaryDirectory(prefix="drilldyn-bench-") as d:
    subprocess.call([exe, "sqlite", d, "500"])
    s = Server(workers=1).start()
    print("nodes sqlite     1 node : %6.1f jobs/s (%d modal.axial jobs)" % (jobs_per_s([s], 0.0), N_JOBS))
    s.stop()
if pg_cluster.find_bin() is None:
    print("# " + pg_cluster.skip_message())
    sys.exit(0)
with pg_cluster.PgCluster() as pg, tempfile.TemporaryDirectory(prefix="drilldyn-bench-") as d:
    subprocess.call([exe, pg.url, d, "500"])
    # the 200 MB upload's memory bound with the bytes going into PostgreSQL in chunks
    print("# bench_upload.py with --store postgresql:", flush=True)
    subprocess.call([sys.executable, os.path.join(HERE, "bench_upload.py")],
                    env=dict(os.environ, DRILLDYN_STORE=pg.url))
    for k in (1, 2, 3):
        nodes = [Server(workers=1, extra=["--store", pg.url]).start() for _ in range(k)]
        print("nodes postgresql %d node%s: %6.1f jobs/s (%d modal.axial jobs)"
              % (k, "s" if k > 1 else " ", jobs_per_s(nodes, 0.1 * k), N_JOBS), flush=True)
        for n in nodes:
            n.stop()
