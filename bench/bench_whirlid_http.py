#!/usr/bin/env python3
"""bench/bench_whirlid_http.py: the whirl-identification bench of the issue end to end through
the live server: a 10^6-sample 3-channel accelerometer log and a 10^6-sample 8-sensor contact
log (raw outputs through a calibration), each uploaded (POST /api/v1/uploads: streamed, hashed,
parsed once to answer columns and rows), then identified (POST /api/v1/jobs?wait=60,
identify.whirl). Target: under 1 s each, upload + job. Prints the split:
  upload   the upload's answer time (transfer, SHA-256, the log parse behind its columns/rows)
  job      the job's run from started_at to finished_at (the worker reads the columns again
           and runs the engine), and the POST ... ?wait answer time around it (queueing, fork,
           result stored)
  result   GET of the result JSON
and, as baselines from the same run: the same upload again (the server hashes the bytes and
finds them stored) and the identical job again (a cache hit: HTTP and store only).
On a machine shared with other work the wall times above wander with its load; the CPU
seconds the server spent (its threads, its reaped job children and its live pool workers,
/proc/PID/stat, 10 ms ticks) on the upload and on the job are printed too, the figure to
compare between runs. Since issue 18 the upload writes the log's column store and the job reads
its channels from it (no text parsed in the job).
Python 3 standard library; DRILLDYN_BIN names the server (default build/drilldyn); the logs
come from the generator of tests/http/test_whirlid_http.py (eq. 7.1-7.8, 7.17, 7.23)."""
import datetime
import json
import math
import os
import sys
import tempfile
import time

sys.dont_write_bytecode = True
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests", "http"))
from drilldyn_http import Server  # noqa: E402
import test_whirlid_http as W  # noqa: E402  (its checks run only as a main program)

N = int(os.environ.get("BENCH_WHIRLID_SAMPLES", "1000000"))
HZ = 1000.0
ANGLES = [0, 41, 87, 133, 182, 229, 274, 318]  # deg, the 8 sensors
CASE = W.BACK  # sec. 7.5 test 2: 470 rpm, omega - Omega = 18.5 Hz


def write_logs(d):
    """The two logs as CSV files under d; returns their paths (written once per run)."""
    acc = os.path.join(d, "accel.csv")
    con = os.path.join(d, "contact.csv")
    with open(acc, "w") as f:
        f.write("time,ax1,ax2,ay\n")
        for r in W.iter_accel(CASE["rpm"], CASE["whirl_hz"], CASE["radius_m"], W.R1, HZ, N, noise=W.NOISE):
            f.write("%.6f,%.6g,%.6g,%.6g\n" % r)
    ang = [math.radians(a) for a in ANGLES]
    with open(con, "w") as f:
        f.write("time," + ",".join("cs%d" % (i + 1) for i in range(8)) + "\n")
        line = "%.6f" + ",%.6g" * 8 + "\n"
        for r in W.iter_contact(CASE["rpm"], CASE["whirl_hz"], CASE["radius_m"], W.RB, W.RH, ang, HZ, N):
            f.write(line % ((r[0],) + tuple(0.8 + 400.0 * x for x in r[1:])))
    return acc, con


def iso(s):
    return datetime.datetime.fromisoformat(s.replace("Z", "+00:00")).timestamp()


TICK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


def server_cpu(srv):
    """CPU seconds of the server so far: user + system of it and of its reaped children
    (the job workers); NaN where /proc is not there."""
    try:
        with open("/proc/%d/stat" % srv.proc.pid) as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return sum(int(x) for x in fields[11:15]) / TICK  # utime stime cutime cstime
    except (OSError, ValueError, IndexError, AttributeError):
        return float("nan")


def tree_cpu(srv):
    """server_cpu plus the CPU seconds of its live children and theirs (the persistent job
    workers of the pool are not reaped between jobs, so their time is not in cutime)."""
    total = server_cpu(srv)
    todo = list(srv.children())
    seen = set()
    while todo:
        pid = todo.pop()
        if pid in seen:
            continue
        seen.add(pid)
        try:
            with open("/proc/%d/stat" % pid) as f:
                fields = f.read().rsplit(")", 1)[1].split()
            total += sum(int(x) for x in fields[11:15]) / TICK
            for t in os.listdir("/proc/%d/task" % pid):
                with open("/proc/%d/task/%s/children" % (pid, t)) as f:
                    todo += [int(x) for x in f.read().split()]
        except (OSError, ValueError):
            pass
    return total


def upload(srv, path):
    with open(path, "rb") as f:
        body = f.read()
    t0 = time.perf_counter()
    st, up, _ = srv.json("POST", "/api/v1/uploads", body, {"Content-Type": "text/csv"}, timeout=300)
    dt = time.perf_counter() - t0
    if st not in (200, 201):
        raise RuntimeError("upload: %s %s" % (st, up))
    return up, dt, len(body)


def job(srv, params):
    t0 = time.perf_counter()
    st, j, _ = srv.submit({"kind": "identify.whirl", "params": params}, wait=60)
    dt = time.perf_counter() - t0
    if st not in (200, 201) or j.get("status") not in ("succeeded",):
        j2 = srv.wait_job(j["id"], timeout=120) if j and j.get("id") else j
        if not j2 or j2.get("status") != "succeeded":
            raise RuntimeError("job: %s %s" % (st, j2))
        dt = time.perf_counter() - t0
        j = j2
    run = iso(j["finished_at"]) - iso(j["started_at"]) if j.get("started_at") and j.get("finished_at") else float("nan")
    t0 = time.perf_counter()
    st, r, _ = srv.json("GET", "/api/v1/jobs/%s/result" % j["id"], timeout=120)
    dr = time.perf_counter() - t0
    return j, r, dt, run, dr


def main():
    tmp = tempfile.TemporaryDirectory(prefix="bench-whirlid-")
    t0 = time.perf_counter()
    acc, con = write_logs(tmp.name)
    print("# bench_whirlid_http: %d samples per log, generated in %.1f s" % (N, time.perf_counter() - t0))
    srv = Server(workers=1).start()
    try:
        cases = [
            ("accelerometers, 3 channels", acc, lambda uid: {
                "upload": uid, "method": "accelerometers",
                "channels": {"time": "time", "ax1": "ax1", "ax2": "ax2", "ay": "ay"},
                "accelerometer_radius": W.R1, "lowpass": "50 Hz"}),
            ("contact sensors, 8 sensors", con, lambda uid: {
                "upload": uid, "method": "contact_sensors",
                "channels": {"time": "time", "sensors": [{"column": "cs%d" % (i + 1), "angle": "%d deg" % a}
                                                         for i, a in enumerate(ANGLES)]},
                "bit_radius": W.RB, "rotation_speed": "470 rpm",
                "calibration": {"output": W.CAL_V, "distance": W.CAL_D}}),
        ]
        print("%-28s %9s %9s %9s %9s %9s %9s  %s" % ("log", "MB", "upload_s", "job_s", "run_s", "result_s",
                                                    "total_s", "vs baseline (re-upload, cached job)"))
        cpu = []
        for name, path, params in cases:
            c0 = tree_cpu(srv)
            up, t_up, size = upload(srv, path)
            c1 = tree_cpu(srv)
            j, r, t_job, t_run, t_res = job(srv, params(up["id"]))
            time.sleep(0.05)  # a per-job child reaped, its time in cutime
            c2 = tree_cpu(srv)
            cpu.append((name, c1 - c0, c2 - c1, len(json.dumps(r))))
            _, t_up2, _ = upload(srv, path)
            _, _, t_job2, _, _ = job(srv, params(up["id"]))
            total = t_up + t_job
            ok = (abs(r["whirl_speed_hz"] - CASE["whirl_hz"]) < 0.02 * abs(CASE["whirl_hz"]))
            print("%-28s %9.1f %9.3f %9.3f %9.3f %9.3f %9.3f  upload x%.1f of %.3f s, job x%.0f of %.4f s%s"
                  % (name, size / 1e6, t_up, t_job, t_run, t_res, total, t_up / t_up2, t_up2,
                     t_job / t_job2, t_job2, "" if ok else "  (WRONG whirl speed %s)" % r["whirl_speed_hz"]))
            print("# %s: %s under the 1 s target (upload + job)" % (name, "" if total < 1.0 else "NOT"))
        for name, cu, cj, rb in cpu:
            print("# server CPU s (its threads and job workers), %-26s upload %.2f  job %.2f  total %.2f  "
                  "(result JSON %.0f kB)%s" % (name, cu, cj, cu + cj, rb / 1e3,
                                               "" if cu + cj < 1.0 else "  NOT under 1 s of CPU"))
    finally:
        srv.stop()


if __name__ == "__main__":
    main()
