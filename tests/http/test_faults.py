"""tests/http/test_faults.py: faults against the live server: kill -9 during a batch and
during an upload, restart, and nothing accepted is lost (every batch job ends, the partial
upload is discarded, PRAGMA integrity_check is ok); a worker that crashes on a job does not
take the server down and the job fails with the reason; a full disk (a small tmpfs this test
mounts, being root, and unmounts) gives 507/503, never corruption, and the server recovers
once space is back."""
import json
import os
import socket
import sqlite3
import subprocess
import sys
import tempfile
import time

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import BIN, Server, axial, heavy, check, done, is_error  # noqa: E402

tmp = tempfile.TemporaryDirectory(prefix="drilldyn-faults-")


def integrity(data_dir):
    con = sqlite3.connect(os.path.join(data_dir, "drilldyn.db"))
    try:
        return con.execute("PRAGMA integrity_check").fetchone()[0]
    finally:
        con.close()


def wait_batch(srv, bid, timeout=45):
    end = time.time() + timeout
    b = None
    while time.time() < end:
        st, b, _ = srv.json("GET", "/api/v1/batches/" + bid)
        if st == 200 and b["status"] in ("succeeded", "failed", "cancelled"):
            return b
        time.sleep(0.2)
    return b


# ---- kill -9 during a batch -------------------------------------------------------------------
data = tmp.name + "/batch"
a = Server(data_dir=data, workers=2).start()
rows = "\n".join("%.3f m" % (5 + 0.003 * i) for i in range(150))
st, b, _ = a.json("POST", "/api/v1/batches", {"base": axial(), "sweep_csv": "model.sections[0].length\n" + rows})
check("a 150-case batch is accepted", st == 201 and b["total"] == 150, (st, b and b.get("total")))
bid = b["id"]
end = time.time() + 20
done_before = 0
while time.time() < end:
    st, cur, _ = a.json("GET", "/api/v1/batches/" + bid)
    done_before = cur["counts"]["succeeded"]
    if done_before >= 3 and a.children():
        break
    time.sleep(0.05)
a.kill9()
check("the server was killed mid-batch with cases done and cases left",
      3 <= done_before < 150, done_before)
check("after kill -9 the database passes integrity_check", integrity(data) == "ok", integrity(data))
b2 = Server(data_dir=data, workers=2).start()
fin = wait_batch(b2, bid, timeout=150)  # ~6 s in an optimised build; sanitizers are slower
check("after the restart the batch is there and every case ends succeeded",
      fin and fin["total"] == 150 and fin["status"] == "succeeded" and fin["counts"]["succeeded"] == 150,
      fin and fin["counts"])
check("the restarted server re-queued the jobs the killed one was running",
      "requeued=" in b2.log_text() and "requeued=0" not in b2.log_text().split("status=started")[-1][:400], "")
st, hd, csv = b2.request("GET", "/api/v1/batches/%s?format=csv" % bid)
check("its summary has 150 rows with a first frequency each",
      st == 200 and csv.count(b"\n") == 151 and csv.count(b",succeeded,") == 150, (st, csv[:200]))
b2.stop()
check("integrity_check is ok after the clean stop", integrity(data) == "ok")

# ---- kill -9 during an upload -----------------------------------------------------------------
data = tmp.name + "/upload"
u = Server(data_dir=data, workers=1).start()
s = socket.create_connection(("127.0.0.1", u.port), timeout=10)
s.sendall(b"POST /api/v1/uploads HTTP/1.1\r\nHost: x\r\nContent-Type: text/csv\r\nContent-Length: 50000000\r\n\r\n"
          b"time,force\n" + b"0.001,1.5\n" * 100000)
time.sleep(0.5)
parts = [f for f in os.listdir(data + "/uploads") if f.endswith(".part")]
check("an upload in flight is a partial file under uploads/", len(parts) == 1, os.listdir(data + "/uploads"))
u.kill9()
s.close()
u2 = Server(data_dir=data, workers=1).start()
left = os.listdir(data + "/uploads")
check("after kill -9 and a restart the partial upload is discarded", not [f for f in left if f.endswith(".part")], left)
st, body = u2.request("POST", "/api/v1/uploads", b"time,force\n0,1\n0.001,2\n", {"Content-Type": "text/csv"})[0::2]
check("uploads work again after the restart", st == 201, (st, body))
u2.stop()
check("integrity_check is ok", integrity(data) == "ok")

# ---- a worker that crashes ---------------------------------------------------------------------
data = tmp.name + "/crash"
c = Server(data_dir=data, workers=1).start()
st, j, _ = c.submit(heavy(91))
kills = 0
# SIGABRT, as a failed assertion or a libc abort would: (a SIGSEGV sent from outside is
# caught by AddressSanitizer in a SANITIZE build, which then exits with a status instead)
for attempt in range(2):  # a crash is retried once (SRV_MAX_ATTEMPTS), then the job fails
    kids = c.wait_children(20)
    if kids:
        os.kill(kids[0], 6)
        kills += 1
        end = time.time() + 10
        while time.time() < end and kids[0] in c.children():
            time.sleep(0.02)
check("the job's worker was killed with SIGABRT on both attempts", kills == 2, kills)
fj = c.wait_job(j["id"], timeout=20)
check("the job fails with worker_crashed and the signal in its reason",
      fj["status"] == "failed" and fj["error"]["code"] == "worker_crashed" and "signal 6" in fj["error"]["message"], fj)
st, h, _ = c.json("GET", "/api/v1/health")
check("the server is still up", st == 200 and h["status"] == "ok", (st, h))
st, ok, _ = c.submit(axial(), wait=30)
check("and runs the next job", ok["status"] == "succeeded", ok)
c.stop()

# ---- a full disk ------------------------------------------------------------------------------
mnt = tmp.name + "/small"
os.makedirs(mnt)
if os.geteuid() != 0:
    print("ok - # SKIP the full-disk checks need root to mount a small tmpfs")
    done()
mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=3m", "tmpfs", mnt], capture_output=True).returncode == 0
check("a 3 MiB tmpfs is mounted for the data directory", mounted)
if mounted:
    try:
        data = mnt + "/data"
        f = Server(data_dir=data, workers=1).start()
        st, j, _ = f.submit(axial(), wait=30)
        check("a job runs on the small disk", st == 201 and j["status"] == "succeeded", (st, j))
        big = b"time,force\n" + b"0.001,1.5\n" * 400000  # 4 MB: more than the disk
        st, hd, body = f.request("POST", "/api/v1/uploads", big, {"Content-Type": "text/csv"})
        check("an upload larger than the free space is 507 insufficient_storage",
              st == 507 and is_error(json.loads(body), "insufficient_storage"), (st, body[:200]))
        check("and leaves no partial file behind", not [x for x in os.listdir(data + "/uploads") if x.endswith(".part")],
              os.listdir(data + "/uploads"))
        filler = mnt + "/filler"
        with open(filler, "wb") as fh:  # fill what is left
            try:
                while True:
                    fh.write(b"\0" * 65536)
                    fh.flush()
            except OSError:
                pass
        sts = []
        for i in range(5):
            st, b, _ = f.submit(axial(length_m="%g m" % (6 + 0.1 * i)))
            sts.append((st, (b or {}).get("error", {}).get("code")))
        check("with the disk full, new jobs are refused 507 or 503 (not 500, not a crash)",
              all(s in (507, 503) or s == 201 for s, _ in sts) and any(s in (507, 503) for s, _ in sts), sts)
        st, h, _ = f.json("GET", "/api/v1/health")
        check("the server keeps answering reads", st == 200, st)
        st, jj, _ = f.json("GET", "/api/v1/jobs/" + j["id"])
        check("and the jobs it had are intact", st == 200 and jj["status"] == "succeeded", (st, jj))
        os.unlink(filler)
        st, j2, _ = f.submit(axial(length_m="7.7 m"), wait=30)
        check("once space is back, jobs are accepted and run again", st == 201 and j2["status"] == "succeeded", (st, j2))
        f.stop()
        check("integrity_check is ok after the full disk", integrity(data) == "ok", integrity(data))
    finally:
        for srv in (locals().get("f"),):
            if srv and srv.proc:
                srv.kill9()
        subprocess.run(["umount", mnt], capture_output=True)
    check("the tmpfs is unmounted again", not os.path.ismount(mnt))
done()
