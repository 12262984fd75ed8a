#!/usr/bin/env python3
"""bench/bench_upload.py: a 200 MB CSV log uploaded to the live server (POST /api/v1/uploads,
DESIGN 5.6: streamed with a size cap, never held whole in memory; issue 18: >= 300 MB/s on
loopback with curl, the bench's own client no slower than curl).
The log is written to a file first (so neither client spends its time making it), then sent
by curl (--data-binary from the file) and by this bench's client (http.client, the file as the
body in 1 MiB blocks), each as a new upload (one byte of a comment differs) and each timed
from the first byte to the answer. Baselines from this run: SHA-256 of the same file by
coreutils' sha256sum and by Python's hashlib (OpenSSL), the hash the server must compute,
since on a CPU without SHA extensions it bounds the upload rate whatever else is done.
Also the server's CPU seconds for an upload (/proc/PID/stat; the hash and the check run in
two threads, so CPU seconds above wall seconds are the overlap) and the peak memory: the
server's VmHWM less its idle VmRSS (after a warm-up upload), target under 64 MB."""
import hashlib
import http.client
import json
import shutil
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


def write_body(path, total, tag):
    """The generated log of exactly total bytes at path (its first line a comment with tag)."""
    with open(path, "wb") as f:
        head = ("# bench upload %s\n" % tag).encode()
        f.write(head)
        for part in body(total - len(head)):
            f.write(part)


def cpu_s(pid):
    """User + system CPU seconds of pid and its threads."""
    with open("/proc/%d/stat" % pid) as f:
        v = f.read().rsplit(")", 1)[1].split()
    return (int(v[11]) + int(v[12])) / float(TICK)


TICK = os.sysconf("SC_CLK_TCK")


def curl_upload(port, path):
    """(status, seconds) of curl sending the file, or None without curl."""
    if not shutil.which("curl"):
        return None
    t0 = time.time()
    out = subprocess.run(["curl", "-s", "-o", "/dev/null", "-w", "%{http_code}", "-H", "Content-Type: text/csv",
                          "-H", "Expect:", "--data-binary", "@" + path, "http://127.0.0.1:%d/api/v1/uploads" % port],
                         capture_output=True, text=True, timeout=600).stdout
    return int(out or 0), time.time() - t0


def client_upload(port, path):
    """(status, seconds, answer) of this bench's client sending the file."""
    t0 = time.time()
    with open(path, "rb") as f:
        c = http.client.HTTPConnection("127.0.0.1", port, timeout=600, blocksize=CHUNK)
        try:
            c.request("POST", "/api/v1/uploads", body=f,
                      headers={"Content-Type": "text/csv", "Content-Length": str(os.path.getsize(path))})
            r = c.getresponse()
            data = r.read()
        finally:
            c.close()
    return r.status, time.time() - t0, data


def hash_rates(path):
    """MB/s of sha256sum and of hashlib over the file (the hash alone, once it is cached)."""
    size = os.path.getsize(path) / 1e6
    rates = {}
    if shutil.which("sha256sum"):
        t0 = time.time()
        subprocess.run(["sha256sum", path], capture_output=True, timeout=600)
        rates["sha256sum"] = size / (time.time() - t0)
    t0 = time.time()
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for blk in iter(lambda: f.read(CHUNK), b""):
            h.update(blk)
    rates["hashlib"] = size / (time.time() - t0)
    return rates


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
        logs = [os.path.join(tmp, "log%d.csv" % i) for i in range(2)]
        for i, p in enumerate(logs):
            write_body(p, TOTAL, i)
        rates = hash_rates(logs[0])
        proc, port = start(os.path.join(tmp, "data"))
        try:
            # warm-up: a small upload, so that idle includes the code paths of an upload
            small = b"time,hookload,disp\n" + b"".join(b"%.3f,1,2\n" % (i * 0.001) for i in range(1000))
            upload(port, small, len(small))
            time.sleep(0.2)
            idle = status_kb(proc.pid)
            c0 = cpu_s(proc.pid)
            cu = curl_upload(port, logs[0])
            c1 = cpu_s(proc.pid)
            st, dt, data = client_upload(port, logs[1])
            c2 = cpu_s(proc.pid)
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
    mb = TOTAL / 1e6
    peak = (after["VmHWM"] - idle["VmRSS"]) / 1024.0
    print("upload of a %.0f MB CSV log (%s rows) through the live server:" % (mb, info.get("rows")))
    if cu:
        print("  curl:         status %d, %.2f s, %6.1f MB/s (target >= 300), server CPU %.2f s"
              % (cu[0], cu[1], mb / cu[1], c1 - c0))
    print("  bench client: status %d, %.2f s, %6.1f MB/s, server CPU %.2f s%s"
          % (st, dt, mb / dt, c2 - c1, "" if st == 201 else "  [upload failed]"))
    if cu:
        print("  ratio bench client / curl: %.2f (target >= 1)" % (cu[1] / dt))
    print("  baseline, SHA-256 alone over the file: %s"
          % ", ".join("%s %.0f MB/s" % kv for kv in sorted(rates.items())))
    if cu and rates:
        print("  ratio curl upload / fastest SHA-256 alone: %.2f (the hash bounds it: no SHA extensions "
              "on this CPU%s)" % (mb / cu[1] / max(rates.values()),
                                  "" if "sha_ni" not in open("/proc/cpuinfo").read() else ", or it has them"))
    print("  server RSS idle %.1f MB, after %.1f MB, high-water mark %.1f MB (idle HWM %.1f MB)"
          % (idle["VmRSS"] / 1024.0, after["VmRSS"] / 1024.0, after["VmHWM"] / 1024.0, idle["VmHWM"] / 1024.0))
    print("  peak above idle: %.1f MB (target < %d MB)" % (peak, TARGET_MB))
    return 0


if __name__ == "__main__":
    sys.exit(main())
