"""tests/http/test_uploads.py: POST /api/v1/uploads against the live server (DESIGN 5.6):
CSV and LAS 2.0 logs streamed to disk, stored once by content hash, malformed logs named by
line and column, the size cap (declared and chunked), media types, partial uploads."""
import hashlib
import json
import os
import re
import socket
import sys
import time

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import Server, check, done, is_error  # noqa: E402

CAP = 64 * 1024
srv = Server(workers=1, config="upload_max = 64K\n").start()
uploads = os.path.join(srv.data_dir, "uploads")


def stray():
    """Temporary files left in the uploads directory."""
    return [f for f in os.listdir(uploads) if f.startswith("tmp-")]


def logs():
    """The stored logs (each has its derived column file <id>.cols beside it, issue 18)."""
    return [f for f in os.listdir(uploads) if not f.startswith("tmp-") and not f.endswith(".cols")]


def post(body, ctype="text/csv"):
    h = {"Content-Type": ctype} if ctype else {}
    return srv.json("POST", "/api/v1/uploads", body, h)


# ---- CSV ------------------------------------------------------------------------------------
rows = 250
csv = "# surface sensor, 2026-03-14\ntime,force,displacement\n" + "".join(
    "%.4f,%.3f,%.6f\n" % (i * 0.002, 1000 + 3.7 * i, 1e-4 * (i % 17)) for i in range(rows))
st, up, _ = post(csv)
sha = hashlib.sha256(csv.encode()).hexdigest()
check("a CSV upload is 201", st == 201, (st, up))
check("its id is the SHA-256 of the content", up and up.get("id") == sha, up)
check("format csv, its columns and rows", up and up.get("format") == "csv" and up.get("rows") == rows and
      [c["name"] for c in up.get("columns", [])] == ["time", "force", "displacement"], up)
path = os.path.join(uploads, sha)
check("the file is stored under its id, byte for byte",
      os.path.exists(path) and open(path, "rb").read() == csv.encode())
st, again, _ = post(csv)
check("the same content again returns the same id", st in (200, 201) and again["id"] == sha, (st, again))
check("and is stored once", sorted(logs()) == [sha], os.listdir(uploads))
check("with its column file beside it", os.path.exists(path + ".cols"), os.listdir(uploads))
st, up2, _ = post(csv.replace("1000", "1001", 1))
check("different content is a different id", st == 201 and up2["id"] != sha, (st, up2))
st, up3, _ = post(csv, ctype=None)
check("a missing Content-Type is accepted", st in (200, 201) and up3["id"] == sha, (st, up3))

# ---- LAS 2.0 --------------------------------------------------------------------------------
las = """~Version information
 VERS.   2.0 : CWLS LOG ASCII STANDARD - VERSION 2.0
 WRAP.   NO  : One line per depth step
~Well information
 STRT.S   0.0 : start
 STOP.S   0.3 : stop
 STEP.S   0.1 : step
 NULL.    -999.25 : null value
 WELL.    A-12 : well
~Curve information
 TIME.S      : time
 AX1 .M/S2   : accelerometer 1
 AX2 .M/S2   : accelerometer 2
~A
0.0  0.125  -0.125
0.1  0.250  -0.250
0.2  0.375  -0.375
0.3  0.500  -0.500
"""
st, lu, _ = post(las, "application/octet-stream")
check("a LAS 2.0 upload is 201 with format las", st == 201 and lu.get("format") == "las", (st, lu))
check("its curves are the columns, with units", lu and [c["name"] for c in lu.get("columns", [])] == ["TIME", "AX1", "AX2"]
      and lu["rows"] == 4, lu)
st, lu2, _ = post(las, "text/plain")
check("the same LAS again returns the same id", st in (200, 201) and lu2["id"] == lu["id"], (st, lu2))

# ---- malformed logs ----------------------------------------------------------------------
st, bad, _ = post("time,force\n0.0,1.5\n0.1,abc\n")
check("a malformed CSV is 422 invalid_log", st == 422 and is_error(bad, "invalid_log"), (st, bad))
msg = (bad or {}).get("error", {}).get("message", "")
check("the message names the line and the column", re.search(r"line 3\b", msg) and re.search(r"column 2\b", msg), msg)
st, bad, _ = post("~A\n1 2\n", "text/plain")
check("a malformed LAS is 422 invalid_log naming a line", st == 422 and is_error(bad, "invalid_log")
      and "line " in bad["error"]["message"], (st, bad))
st, bad, _ = post("")
check("an empty upload is 400 empty_body", st == 400 and is_error(bad, "empty_body"), (st, bad))
check("its message names the curl -d @FILE mistake",
      "@FILE" in (bad or {}).get("error", {}).get("message", ""), bad)
# a job or batch POST with no body at all (no Content-Length: curl -d @- of an empty pipe
# sends one of 0; http.client sends none for a None body) is 400 empty_body too
for what, url in (("job", "/api/v1/jobs"), ("batch", "/api/v1/batches")):
    for body in (None, b""):
        st, hd, raw = srv.request("POST", url, body, {"Content-Type": "application/json"})
        try:
            e = json.loads(raw)
        except ValueError:
            e = None
        check("a %s POST with %s is 400 empty_body" % (what, "no body" if body is None else "an empty body"),
              st == 400 and is_error(e, "empty_body") and "@FILE" in e["error"]["message"], (st, raw[:200]))
check("rejected uploads leave no file behind", stray() == [] and len(logs()) == 3 and
      len(os.listdir(uploads)) == 6, os.listdir(uploads))

# ---- the cap -------------------------------------------------------------------------------
line, head = srv.raw_head_only("POST", "/api/v1/uploads", {"Content-Type": "text/csv",
                                                         "Content-Length": str(CAP + 1)})
check("a declared upload past upload_max is 413 before it is read", " 413 " in line, line)
check("the 413 has the error body", b'"too_large"' in head, head[-200:])
line = srv.chunked_post("/api/v1/uploads", "text/csv", 3 * CAP, chunk=8192, fill=b"1")
check("a chunked upload past upload_max is 413", " 413 " in line, line)
check("the over-cap upload left nothing on disk", stray() == [] and len(os.listdir(uploads)) == 6, os.listdir(uploads))
ok_csv = "t,v\n" + "".join("%d,%d\n" % (i, i) for i in range(6000))
ok_csv = ok_csv[:CAP - 200].rsplit("\n", 1)[0] + "\n"
st, fit, _ = post(ok_csv)
check("an upload just under the cap is accepted", st == 201, (st, fit))
line = srv.chunked_post("/api/v1/uploads", "text/csv", 64 << 20, chunk=65536, fill=b"1")
check("an endless chunked upload is cut off (413 or a closed connection), not stored",
      " 413 " in line or line.startswith("error") or line == "", line)

# ---- media types -----------------------------------------------------------------------------
for ctype in ("application/json", "multipart/form-data; boundary=x", "application/x-www-form-urlencoded"):
    st, body, _ = post("t,v\n1,2\n", ctype)
    check("an upload as %s is 415" % ctype.split(";")[0], st == 415 and is_error(body, "unsupported_media_type"), (st, body))

# ---- a partial upload is discarded ---------------------------------------------------------
s = socket.create_connection(("127.0.0.1", srv.port), timeout=5)
s.sendall(b"POST /api/v1/uploads HTTP/1.1\r\nHost: x\r\nContent-Type: text/csv\r\n"
          b"Content-Length: 50000\r\n\r\ntime,force\n" + b"0.5,1.5\n" * 2000)
time.sleep(0.3)
mid = stray()
s.close()
end = time.time() + 5
while stray() and time.time() < end:
    time.sleep(0.05)
check("a partial upload is streamed to a temporary file", len(mid) == 1, mid)
check("and discarded when the client goes away", stray() == [], stray())
check("no upload is stored for it", len(logs()) == 4 and len(os.listdir(uploads)) == 8, os.listdir(uploads))

st, h, _ = srv.json("GET", "/api/v1/health")
check("the server still answers after the bad uploads", st == 200 and h["status"] == "ok", st)
rc = srv.stop()
check("it stops with 0", rc == 0, rc)
done()
