#!/usr/bin/env python3
"""tests/http/test_columns.py: the column store of uploads (issue 18). An upload writes its typed
binary columns beside the log (DATA/uploads/<id>.cols) while it is checked; a job reads its
channels from them without parsing text. Checked here against independent references:
  - the column file, decoded here with struct from its documented layout (api/upload.c), holds
    exactly the numbers Python's float() reads from the CSV text (both are correctly rounded,
    so equality is exact), with the names and units of the header;
  - a job on the columns identifies the whirl of a log generated from the thesis' kinematics
    (eq. 7.1-7.8, 7.17; generator of test_whirlid_http.py) within that test's tolerances;
  - a corrupted (flipped byte), truncated or missing column file is detected and rebuilt from
    the log (the rebuilt file is byte for byte the one the upload wrote) and the job's answer
    is the same; a log that no longer parses behind a bad column file is refused (the job
    fails invalid_log), never read from stale columns.
Python 3 standard library only."""
import os
import struct
import sys

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import Server, check, done  # noqa: E402
import test_whirlid_http as W  # noqa: E402  (its checks run only as a main program)

# magic, order, ncols, nrows, block_rows, format, has_null, null value, id, names' check, check
HEADER = struct.Struct("<8sIIQQIId64s8s8sQq16x")  # ... the log's size and mtime (ns), padding
assert HEADER.size == 160
COLUMN = struct.Struct("<64s32s")  # api_log_column: name, unit


def decode(path):
    """(header dict, [(name, unit)], {name: [values]}) of a column file."""
    raw = open(path, "rb").read()
    magic, order, ncols, nrows, block_rows, fmt, has_null, null, uid, _, _, lsize, _ = HEADER.unpack_from(raw, 0)
    cols = []
    for j in range(ncols):
        n, u = COLUMN.unpack_from(raw, HEADER.size + j * COLUMN.size)
        cols.append((n.split(b"\0")[0].decode(), u.split(b"\0")[0].decode()))
    off = HEADER.size + ncols * COLUMN.size
    values = {c[0]: [] for c in cols}
    r0 = 0
    while r0 < nrows:
        n = min(block_rows, nrows - r0)
        for j in range(ncols):
            values[cols[j][0]] += struct.unpack_from("<%dd" % n, raw, off)
            off += 8 * n
        r0 += n
    hdr = dict(magic=magic, order=order, ncols=ncols, nrows=nrows, format=fmt, id=uid.split(b"\0")[0].decode(),
               size_ok=off == len(raw), log_size=lsize)
    return hdr, cols, values


def main():
    srv = Server(workers=1).start()
    uploads = os.path.join(srv.data_dir, "uploads")
    n = 6000
    rows = W.accel_rows(W.BACK["rpm"], W.BACK["whirl_hz"], W.BACK["radius_m"], W.R1, W.HZ, n,
                        noise=W.NOISE, seed=31)
    text = "# columns test\ntime [s],ax1 [m/s2],ax2 [m/s2],ay\n" + "".join("%.6f,%.9g,%.9g,%.9g\n" % r for r in rows)
    st, up, _ = srv.json("POST", "/api/v1/uploads", text, {"Content-Type": "text/csv"})
    check("the log is uploaded (201, 4 columns, %d rows)" % n, st == 201 and up and up.get("rows") == n, (st, up))
    uid = up["id"]
    cols_path = os.path.join(uploads, uid + ".cols")
    check("its column file is written at upload", os.path.exists(cols_path), os.listdir(uploads))
    hdr, cols, values = decode(cols_path)
    check("the header: magic, this host's byte order, 4 columns, %d rows, csv, the upload id" % n,
          hdr["magic"] == b"DDCOLS1\n" and hdr["order"] == 0x01020304 and hdr["ncols"] == 4 and
          hdr["nrows"] == n and hdr["format"] == 0 and hdr["id"] == uid and hdr["size_ok"] and
          hdr["log_size"] == len(text), hdr)
    check("names and units as the CSV header gives them",
          cols == [("time", "s"), ("ax1", "m/s2"), ("ax2", "m/s2"), ("ay", "")], cols)
    ref = [line.split(",") for line in text.splitlines()[2:]]
    exact = all(values[c[0]] == [float(r[j]) for r in ref] for j, c in enumerate(cols))
    check("every value is exactly the CSV number (float() of the text)", exact)
    good = open(cols_path, "rb").read()

    params = {"upload": uid, "method": "accelerometers",
              "channels": {"time": "time", "ax1": "ax1", "ax2": "ax2", "ay": "ay"},
              "accelerometer_radius": "3.5 in", "lowpass": "50 Hz"}

    def run(lowpass, label):
        p = dict(params, lowpass=lowpass)
        st, j, _ = srv.submit({"kind": "identify.whirl", "params": p}, wait=60)
        if j and j.get("status") not in ("succeeded", "failed", "cancelled"):
            j = srv.wait_job(j["id"])
        ok = j and j.get("status") == "succeeded"
        r = srv.json("GET", "/api/v1/jobs/%s/result" % j["id"])[1] if ok else None
        return j, r

    def whirl_ok(label, r):
        check(label + ": whirl %.3f Hz within 2 %%, radius within 5 %%" % W.BACK["whirl_hz"],
              r and W.rel(r["whirl_speed_hz"], W.BACK["whirl_hz"]) < W.TOL_WHIRL and
              W.rel(r["whirl_radius_m"], W.BACK["radius_m"]) < W.TOL_RADIUS and r.get("regime") == "backward",
              r and {k: r.get(k) for k in ("whirl_speed_hz", "whirl_radius_m", "regime")})

    j, r0 = run("50 Hz", "columns")
    check("a job on the column store succeeds", j and j.get("status") == "succeeded", j)
    whirl_ok("from the columns", r0)

    # each case: damage the column file, run a job that is not a cache hit, see it rebuilt
    cases = [("a flipped byte in the data", lambda b: b[:-100] + bytes([b[-100] ^ 0x10]) + b[-99:], "49 Hz"),
             ("a flipped byte in a column name", lambda b: b[:130] + bytes([b[130] ^ 0x01]) + b[131:], "48 Hz"),
             ("a truncated file", lambda b: b[:len(b) // 2], "47 Hz"),
             ("a header of another upload", lambda b: b[:40] + b"0" * 64 + b[104:], "46 Hz"),
             ("a missing file (another node's first use)", None, "45 Hz")]
    for what, damage, lp in cases:
        if damage:
            with open(cols_path, "wb") as f:
                f.write(damage(good))
        else:
            os.unlink(cols_path)
        j, r = run(lp, what)
        check("%s: the job still succeeds" % what, j and j.get("status") == "succeeded", j)
        whirl_ok(what, r)
        now = open(cols_path, "rb").read() if os.path.exists(cols_path) else b""
        check("%s: the column file is rebuilt, byte for byte" % what, now == good,
              (len(now), len(good), [i for i in range(min(len(now), len(good))) if now[i] != good[i]][:40]))

    # the log itself broken behind a bad column file: refused, not read from stale columns
    with open(cols_path, "wb") as f:
        f.write(good[:-8])
    with open(os.path.join(uploads, uid), "a") as f:
        f.write("1.0,oops,2,3\n")
    j, _ = run("44 Hz", "broken log")
    err = (j or {}).get("error") or {}
    check("a broken log behind a bad column file: the job fails invalid_log naming the line",
          j and j.get("status") == "failed" and err.get("code") == "invalid_log" and "oops" in err.get("message", ""),
          j)

    srv.stop()
    check("the server log has no sanitizer report", "Sanitizer" not in srv.log_text())
    done()


if __name__ == "__main__":
    main()
