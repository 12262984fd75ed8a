"""tests/http/test_storage.py: a full disk (issue 19): the data directory is a small tmpfs
of its own (mounted here, so root only; skipped loudly otherwise). A result that does not fit
fails its job at once with insufficient_storage (not left running until its lease expires),
the SQLite WAL is truncated after that failed transaction, an upload that overflows the disk
answers 507, and once space is freed the server works on."""
import os
import subprocess
import sys
import tempfile
import time

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import SLOW, Server, axial, check, done, is_error  # noqa: E402

# The file system: big enough for the database, its WAL and a few small jobs, far smaller
# than the results below.
FS_MB = 16

tmp = tempfile.TemporaryDirectory(prefix="drilldyn-storage-")
data = os.path.join(tmp.name, "data")  # the mount point; the server's log stays outside it
os.makedirs(data)
mounted = os.geteuid() == 0 and subprocess.call(
    ["mount", "-t", "tmpfs", "-o", "size=%dm" % FS_MB, "tmpfs", data]) == 0
if not mounted:
    msg = "test_storage SKIPPED: mounting a %d MB tmpfs needs root" % FS_MB
    print("# " + msg, flush=True)
    sys.stderr.write("\n*** %s ***\n\n" % msg)
    sys.exit(0)


def free_bytes():
    s = os.statvfs(data)
    return s.f_bavail * s.f_frsize


def fill(leave):
    """A filler file that leaves about leave bytes free."""
    with open(os.path.join(data, "filler"), "ab") as f:
        f.write(b"\0" * max(0, free_bytes() - leave))
        f.flush()
        os.fsync(f.fileno())


def big(tag):
    """A request whose result is several MB (100 modes of 1000 shape points: about 3 MB)."""
    return axial("%.4f m" % (5 + 1e-4 * tag), modes=100, shape_points=1000, max_frequency="1000 Hz")


srv = None
try:
    srv = Server(data_dir=data, workers=1, config="job_time_limit = 60\n").start()
    st, ok, _ = srv.submit(axial("5.5 m"), wait=30)
    check("a small job succeeds on the small file system", st in (200, 201) and ok["status"] == "succeeded", (st, ok))
    # the size of a big result, measured with room to spare
    st, b0, _ = srv.submit(big(0), wait=60)
    st, hd, body = srv.request("GET", "/api/v1/jobs/%s/result" % b0["id"]) if b0 else (0, {}, b"")
    size = len(body)
    check("a big result fits while there is room (%d bytes)" % size,
          b0 and b0["status"] == "succeeded" and size > 2 << 20, (b0 and b0.get("status"), size))

    st, hd, m = srv.request("GET", "/metrics")
    got = [ln for ln in m.decode().splitlines() if ln.startswith("drilldyn_store_bytes ")]
    check("/metrics gauges the store's size, which holds the big result",
          st == 200 and len(got) == 1 and int(got[0].split()[1]) > size, (st, got, size))

    # ---- the disk is full: the result does not fit ------------------------------------------
    fill(256 << 10)
    t = time.time()
    st, j, _ = srv.submit(big(1))
    f = srv.wait_job(j["id"], timeout=60) if st in (200, 201, 202) else None
    secs = time.time() - t
    for line in srv.log_text().splitlines():
        if "event=server" in line or (j and j.get("id", "-") in line and "event=job" in line):
            print("# " + line)
    check("a result that cannot be stored fails its job with insufficient_storage",
          f and f["status"] == "failed" and f.get("error", {}).get("code") == "insufficient_storage", f)
    # the lease is SRV_LEASE_S (60 s or more) and a retry would run the job again: the job
    # is over within a fraction of that, attempt 1
    check("  at once (%.1f s, one attempt), not when its lease expires" % secs,
          f and f["attempts"] == 1 and secs < 30 * SLOW, (secs, f and f.get("attempts")))
    check("  the message says the disk is full", f and "disk is full" in f.get("error", {}).get("message", ""),
          f and f.get("error"))
    wal = os.path.join(data, "drilldyn.db-wal")
    wal_size = os.path.getsize(wal) if os.path.exists(wal) else 0
    # without the checkpoints (before a large group, after its failure) the WAL keeps the
    # frames of the failed transaction, all the space there was; after them only the
    # failure's few pages
    check("the WAL is truncated after the failed transaction (%d bytes)" % wal_size,
          wal_size < 64 << 10, wal_size)
    check("  so the space it took is free again (%d bytes)" % free_bytes(), free_bytes() > 128 << 10)
    st, cur, _ = srv.json("GET", "/api/v1/jobs/" + b0["id"])
    check("the store still answers", st == 200 and cur["status"] == "succeeded", (st, cur))

    # ---- an upload larger than the free space -----------------------------------------------
    fill(128 << 10)
    body = b"t,v\n" + b"".join(b"%d,%d\n" % (i, i % 7) for i in range(200000))
    st, b, _ = srv.json("POST", "/api/v1/uploads", body, {"Content-Type": "text/csv"})
    check("an upload that overflows the disk answers 507 insufficient_storage",
          st == 507 and is_error(b, "insufficient_storage"), (st, b))
    up = os.path.join(data, "uploads")
    check("  and leaves no partial file", not [n for n in os.listdir(up) if n.startswith("tmp-")]
          if os.path.isdir(up) else True, os.listdir(up) if os.path.isdir(up) else None)

    # ---- space freed: the server works on -------------------------------------------------------
    os.unlink(os.path.join(data, "filler"))
    st, again, _ = srv.submit(big(1), wait=60)
    check("once space is freed the same request runs again and succeeds",
          st in (200, 201) and again["status"] == "succeeded" and again["id"] != j["id"], (st, again and again.get("status")))
    st, b, _ = srv.json("POST", "/api/v1/uploads", body, {"Content-Type": "text/csv"})
    check("  and the upload is stored", st == 201, (st, b))
    rc = srv.stop()
    check("the server stops with 0", rc == 0, rc)
    srv = None
finally:
    if srv:
        srv.stop()
    subprocess.call(["umount", "-l", data])
done()
