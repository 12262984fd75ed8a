#!/usr/bin/env python3
"""bench/bench_upload.py: the peak memory of the live server while a 200 MB CSV log is uploaded
(POST /api/v1/uploads, DESIGN 5.6: streamed with a size cap, never held whole in memory).
Starts DRILLDYN_BIN on an ephemeral port over a temporary data directory, reads the server's
VmRSS and VmHWM from /proc/PID/status when idle (after a small warm-up upload), streams the body
in 1 MB chunks from a generator with a Content-Length (http.client), and reads them again.
Target: the high-water mark less the idle resident size under 64 MB. Also prints MB/s."""
import http.client
import json
import os
import select
import subprocess
import sys
import tempfile
import time

BIN = os.environ.get("DRILLDYN_BIN", "build/drilldyn")
TOTAL = int(os.environ.get("BENCH_UPLOAD_BYTES", str(200 * 1000 * 1000)))
CHUNK = 1 << 20
TARGET_MB = 64


def status_kb(pid):
    """{'VmRSS': kB, 'VmHWM': kB} of pid."""
    out = {}
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            k, _, v = line.partition(":")
            if k in ("VmRSS", "VmHWM"):
                out[k] = int(v.split()[0])
    return out


def rows_block():
    """About 1 MB of CSV rows (time, force, displacement); the body repeats it with the time
    column continuing, so the log is a valid, evenly sampled one."""
    return ["%.4f,%.3f,%.9f\n" % (i * 0.001, 12000 + 3.7 * (i % 977), 1e-4 * (i % 131)) for i in range(1 << 15)]


def body(total):
    """A generator of exactly total bytes: a header, then rows, cut on a row boundary and padded
    with '#' comment lines (ignored by the parser) to the exact length."""
    head = b"time,hookload,disp\n"
    sent = len(head)
    yield head
    block = rows_block()
    n = 0
    buf = []
    size = 0
    while True:
        for r in block:
            t = n * 0.001
            line = ("%.3f" % t) + r[r.index(","):]
            n += 1
            b = line.encode()
            if sent + size + len(b) + 2 > total:
                if buf:
                    yield b"".join(buf)
                    sent += size
                pad = total - sent
                if pad >= 2:
                    yield b"#" + b" " * (pad - 2) + b"\n"
                elif pad == 1:
                    yield b"\n"
                return
            buf.append(b)
            size += len(b)
            if size >= CHUNK:
                yield b"".join(buf)
                sent += size
                buf, size = [], 0


def start(data_dir):
    args = [BIN, "--listen", "127.0.0.1:0", "--data", data_dir, "--workers", "1"]
    if os.environ.get("DRILLDYN_STORE"):  # bench_nodes.py: the same upload into PostgreSQL
        args += ["--store", os.environ["DRILLDYN_STORE"]]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    line = b""
    end = time.time() + 15
    while not line.endswith(b"\n") and time.time() < end:
        r, _, _ = select.select([proc.stdout], [], [], 0.2)
        if r:
            ch = os.read(proc.stdout.fileno(), 1)
            if not ch:
                break
            line += ch
    text = line.decode(errors="replace").strip()
    if not text.startswith("listening on http://127.0.0.1:"):
        proc.kill()
        raise RuntimeError("server did not start: %r" % text)
    return proc, int(text.rsplit(":", 1)[1])


def upload(port, gen, length):
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=600)
    try:
        c.request("POST", "/api/v1/uploads", body=gen, headers={"Content-Type": "text/csv",
                                                                 "Content-Length": str(length)})
        r = c.getresponse()
        return r.status, r.read()
    finally:
        c.close()


def main():
    if not os.path.exists(BIN):
        print("bench_upload: %s not built" % BIN)
        return 0
    with tempfile.TemporaryDirectory(prefix="drilldyn-bench-up-") as tmp:
        proc, port = start(os.path.join(tmp, "data"))
        try:
            # warm-up: a small upload, so that idle includes the code paths of an upload
            small = b"time,hookload,disp\n" + b"".join(b"%.3f,1,2\n" % (i * 0.001) for i in range(1000))
            upload(port, small, len(small))
            time.sleep(0.2)
            idle = status_kb(proc.pid)
            t0 = time.time()
            st, data = upload(port, body(TOTAL), TOTAL)
            dt = time.time() - t0
            after = status_kb(proc.pid)
        finally:
            proc.terminate()
            try:
                proc.wait(30)
            except subprocess.TimeoutExpired:
                proc.kill()
    try:
        info = json.loads(data)
    except ValueError:
        info = {}
    peak = (after["VmHWM"] - idle["VmRSS"]) / 1024.0
    print("upload of a %.0f MB CSV log through the live server:" % (TOTAL / 1e6))
    print("  status %d, rows %s, %.1f s, %.1f MB/s" % (st, info.get("rows"), dt, TOTAL / 1e6 / dt))
    print("  server RSS idle %.1f MB, after %.1f MB, high-water mark %.1f MB (idle HWM %.1f MB)"
          % (idle["VmRSS"] / 1024.0, after["VmRSS"] / 1024.0, after["VmHWM"] / 1024.0, idle["VmHWM"] / 1024.0))
    print("  peak above idle: %.1f MB (target < %d MB)%s" % (peak, TARGET_MB,
                                                            "" if st == 201 else "  [upload failed]"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
