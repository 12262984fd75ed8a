#!/usr/bin/env python3
"""tests/http/test_upload_speed.py: a big upload (issue 18): a 64 MB CSV log generated here,
sent with a Content-Length in 1 MiB blocks. Checked: 201 with the row count the generator
wrote, the id is the SHA-256 of the bytes (hashlib, independent of the server's GnuTLS), the
stored log is the bytes, the column file beside it records every row (its header, decoded as
test_columns.py does), and the memory bound: the server's high-water mark grows by less than
64 MB over its idle size (DESIGN 5.6: streamed, never held whole; the hash and the check run
beside the receive with one column block and a line buffer each). A floor on the rate (2 MB/s,
divided by DRILLDYN_TEST_SLOW) catches a per-byte regression without failing on a loaded
machine; make bench measures the rate itself. The same upload sent chunked (no length) gives
the same id. Python 3 standard library only."""
import hashlib
import http.client
import os
import struct
import sys
import time

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import SLOW, Server, check, done  # noqa: E402

TOTAL = 64 << 20
BLOCK = 1 << 20


def make_log(path):
    """A log of exactly TOTAL bytes: a header, rows of time and two channels, '#' padding.
    Returns (rows, sha256 hex)."""
    h = hashlib.sha256()
    rows = 0
    with open(path, "wb") as f:
        head = b"time [s],hookload [N],disp [m]\n"
        f.write(head)
        h.update(head)
        size = len(head)
        base = ["%.3f,%.9g\n" % (12000 + 3.7 * (i % 977), 1e-4 * (i % 131)) for i in range(4096)]
        while True:
            chunk = "".join("%.4f,%s" % ((rows + i) * 1e-3, base[(rows + i) % 4096]) for i in range(20000)).encode()
            if size + len(chunk) > TOTAL - 4096:
                break
            f.write(chunk)
            h.update(chunk)
            size += len(chunk)
            rows += 20000
        while True:
            line = ("%.4f,%s" % (rows * 1e-3, base[rows % 4096])).encode()
            if size + len(line) + 2 > TOTAL:
                break
            f.write(line)
            h.update(line)
            size += len(line)
            rows += 1
        pad = b"#" + b" " * (TOTAL - size - 2) + b"\n"
        f.write(pad)
        h.update(pad)
    return rows, h.hexdigest()


def status_kb(pid, key):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith(key + ":"):
                return int(line.split()[1])
    return 0


def send(port, path, chunked=False):
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=600, blocksize=BLOCK)
    try:
        with open(path, "rb") as f:
            if chunked:
                c.request("POST", "/api/v1/uploads", body=iter(lambda: f.read(BLOCK), b""),
                          headers={"Content-Type": "text/csv"}, encode_chunked=True)
            else:
                c.request("POST", "/api/v1/uploads", body=f,
                          headers={"Content-Type": "text/csv", "Content-Length": str(TOTAL)})
        r = c.getresponse()
        import json
        return r.status, json.loads(r.read() or b"null")
    finally:
        c.close()


def main():
    srv = Server(workers=1).start()
    path = os.path.join(srv.data_dir, "big.csv")
    rows, sha = make_log(path)
    small = b"t,v\n" + b"".join(b"%d,%d\n" % (i, i) for i in range(2000))
    srv.json("POST", "/api/v1/uploads", small, {"Content-Type": "text/csv"})
    time.sleep(0.2)
    idle = status_kb(srv.proc.pid, "VmRSS")
    t0 = time.time()
    st, up = send(srv.port, path)
    dt = time.time() - t0
    hwm = status_kb(srv.proc.pid, "VmHWM")
    check("a 64 MB upload is 201 with its %d rows" % rows, st == 201 and up and up.get("rows") == rows, (st, up))
    check("its id is the SHA-256 of the bytes", up and up.get("id") == sha, (up or {}).get("id"))
    stored = os.path.join(srv.data_dir, "uploads", sha)
    check("the stored log is the bytes", os.path.exists(stored) and os.path.getsize(stored) == TOTAL)
    cols = stored + ".cols"
    ok = False
    if os.path.exists(cols):
        with open(cols, "rb") as f:
            hdr = f.read(160)
        magic, _, ncols, nrows = struct.unpack_from("<8sIIQ", hdr)
        ok = magic == b"DDCOLS1\n" and ncols == 3 and nrows == rows and \
            os.path.getsize(cols) == 160 + 96 * 3 + 8 * 3 * rows
    check("its column file holds 3 float64 columns of every row", ok)
    grow = (hwm - idle) / 1024.0
    check("the server's memory grew by %.1f MB (< 64 MB) for it" % grow, grow < 64, (idle, hwm))
    rate = TOTAL / 1e6 / dt
    check("%.0f MB/s, above a floor of %.1f MB/s (make bench measures the rate)" % (rate, 2.0 / SLOW),
          rate > 2.0 / SLOW, dt)
    st, up2 = send(srv.port, path, chunked=True)
    check("sent chunked (no length) it is the same upload (200, same id)", st == 200 and up2 and
          up2.get("id") == sha and up2.get("rows") == rows, (st, up2))
    os.unlink(path)
    srv.stop()
    check("the server log has no sanitizer report", "Sanitizer" not in srv.log_text())
    done()


if __name__ == "__main__":
    main()
