"""tests/http/test_hostile.py: hostile and malformed requests against the live server (STYLE:
Redis sends itself *3000000000). Each one must get its 4xx (with the JSON error shape when
the request reached the API) and the server must keep answering: after every request a
health check must be 200. Deep JSON, huge arrays, NaN and Inf, 1e308 lengths, overlong
strings, bad UTF-8, broken HTTP, oversized heads and bodies, slow-drip bodies, slowloris
heads, and many connections from one address."""
import json
import os
import socket
import sys
import threading
import time

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import Server, axial, check, done, is_error  # noqa: E402

srv = Server(workers=1, config="connection_timeout = 2\nper_ip_limit = 8\n").start()
JOBS = "/api/v1/jobs"


def alive():
    try:
        st, h, _ = srv.json("GET", "/api/v1/health", timeout=10)
        return st == 200 and h["status"] == "ok"
    except OSError:
        return False


def raw(data, timeout=10, shut=True):
    """Sends raw bytes; returns the status code of the answer (0 when the server closed the
    connection without one)."""
    s = socket.create_connection(("127.0.0.1", srv.port), timeout=timeout)
    try:
        s.sendall(data)
        if shut:
            s.shutdown(socket.SHUT_WR)
        got = b""
        while b"\r\n" not in got:
            d = s.recv(4096)
            if not d:
                break
            got += d
        line = got.split(b"\r\n", 1)[0].split()
        return int(line[1]) if len(line) >= 2 and line[1].isdigit() else 0
    except OSError:
        return 0
    finally:
        s.close()


def post_body(body, path=JOBS, ctype="application/json"):
    st, hd, data = srv.request("POST", path, body=body, headers={"Content-Type": ctype})
    try:
        return st, json.loads(data)
    except ValueError:
        return st, None


def expect(name, st, body, statuses, code=None):
    check("%s -> %s" % (name, "/".join(map(str, statuses))),
          st in statuses and (body is None or is_error(body, code)), (st, body))
    check("  and the server still answers after it", alive())


def job_with(mut):
    r = axial()
    mut(r)
    return json.dumps(r).encode()


def sec(r, **kw):
    r["model"]["sections"][0].update(kw)


# ---- malformed and abusive JSON ---------------------------------------------------------------
cases = [
    ("100 000-deep arrays", b"[" * 100000 + b"]" * 100000, (400, 413, 422), None),
    ("5 000-deep objects", b'{"a":' * 5000 + b"1" + b"}" * 5000, (400, 413, 422), None),
    ("deep nesting inside params", job_with(lambda r: r["params"].update(x=json.loads("[" * 200 + "]" * 200))),
     (400, 422), None),
    ("an unclosed deep array (no end)", b"[" * 500000, (400, 413, 422), None),
    ("100 000 sections", job_with(lambda r: r["model"].update(sections=[{}] * 100000)), (413, 422), None),
    ("200 000 components", json.dumps(dict(axial(), model=dict(axial()["model"], components=[1] * 200000))).encode(),
     (413, 422), None),
    ("a NaN literal", job_with(lambda r: sec(r, length=0)).replace(b'"length": 0', b'"length": NaN'), (400,), "invalid_json"),
    ("an Infinity literal", job_with(lambda r: sec(r, length=0)).replace(b'"length": 0', b'"length": Infinity'), (400,),
     "invalid_json"),
    ("a length of 1e308 m", job_with(lambda r: sec(r, length=1e308)), (422,), None),
    ("a length of 1e999 (overflows a double)", job_with(lambda r: sec(r, length=0)).replace(b'"length": 0', b'"length": 1e999'),
     (400, 422), None),
    ("a length of -0", job_with(lambda r: sec(r, length=-0.0)), (422,), None),
    ("a length string \"1e400 m\"", job_with(lambda r: sec(r, length="1e400 m")), (422,), None),
    ("a length string \"nan m\"", job_with(lambda r: sec(r, length="nan m")), (422,), None),
    ("a length string \"inf m\"", job_with(lambda r: sec(r, length="inf m")), (422,), None),
    ("a length in a 10 000-character unit", job_with(lambda r: sec(r, length="5 " + "m" * 10000)), (422,), None),
    ("a 100 000-character kind", job_with(lambda r: r.update(kind="k" * 100000)), (422,), None),
    ("a 300 000-character section name", job_with(lambda r: sec(r, name="n" * 300000)), (422,), None),
    ("a 100 000-character label", job_with(lambda r: r.update(label="l" * 100000)), (422,), None),
    ("invalid UTF-8 bytes in a string", job_with(lambda r: sec(r, name="XX")).replace(b'"XX"', b'"\xff\xfe"'), (400,),
     "invalid_json"),
    ("an overlong UTF-8 encoding of '/'", job_with(lambda r: sec(r, name="XX")).replace(b'"XX"', b'"\xc0\xaf"'), (400,),
     "invalid_json"),
    ("a truncated UTF-8 sequence", job_with(lambda r: sec(r, name="XX")).replace(b'"XX"', b'"\xe2\x82"'), (400,),
     "invalid_json"),
    ("a lone surrogate escape", job_with(lambda r: sec(r, name="XX")).replace(b'"XX"', b'"\\ud800"'), (400, 422), None),
    ("a NUL escape in a string", job_with(lambda r: sec(r, name="XX")).replace(b'"XX"', b'"a\\u0000b"'), (400, 422), None),
    ("duplicate keys", b'{"kind":"modal.axial","kind":"modal.axial","model":{},"params":{}}', (400,), "invalid_json"),
    ("an empty body", b"", (400,), "empty_body"),
    ("a body of white space only", b" \n\t\n", (400,), "empty_body"),
    ("the body null", b"null", (400, 422), None),
    ("an array body", b"[1,2,3]", (400, 422), None),
    ("a number body", b"12345", (400, 422), None),
    ("trailing garbage after the object", json.dumps(axial()).encode() + b"xyz", (400,), "invalid_json"),
    ("an unknown field", job_with(lambda r: r.update(colour="red")), (422,), "unknown_field"),
    ("kind as a number", job_with(lambda r: r.update(kind=7)), (422,), None),
    ("modes = 1e9", job_with(lambda r: r["params"].update(modes=10 ** 9)), (422,), None),
    ("modes = -1", job_with(lambda r: r["params"].update(modes=-1)), (422,), None),
    ("modes = 2.5", job_with(lambda r: r["params"].update(modes=2.5)), (422,), None),
    ("modes = 2^64", job_with(lambda r: r["params"].update(modes=2 ** 64)), (400, 422), None),
    ("no sections", job_with(lambda r: r["model"].update(sections=[])), (422,), None),
    ("inner diameter >= outer", job_with(lambda r: sec(r, inner_diameter="13 in")), (422,), None),
    ("a length in kg", job_with(lambda r: sec(r, length="5 kg")), (422,), None),
    ("an unknown unit", job_with(lambda r: sec(r, length="5 furlongs")), (422,), None),
    ("a max_frequency of 1e308 Hz", job_with(lambda r: r["params"].update(max_frequency="1e308 Hz")), (422,), None),
]
for name, body, statuses, code in cases:
    st, b = post_body(body)
    expect("POST a job with " + name, st, b, statuses, code)

# ---- batches and uploads ----------------------------------------------------------------------
for name, body, statuses in (
        ("jobs as an object", {"jobs": {}}, (422,)),
        ("a sweep with 100 000 columns", {"base": axial(), "sweep_csv": ",".join(["params.modes"] * 100000) + "\n1\n"},
         (422,)),
        ("a sweep of one 2 MB line", {"base": axial(), "sweep_csv": "params.modes\n" + "9" * 2000000}, (422,)),
        ("a sweep path 10 000 levels deep", {"base": axial(), "sweep_csv": ".".join(["params"] * 10000) + "\n1\n"}, (422,)),
        ("a sweep index of 10^18", {"base": axial(), "sweep_csv": "model.sections[1000000000000000000].length\n5 m\n"},
         (422,))):
    st, b = post_body(json.dumps(body).encode(), "/api/v1/batches")
    expect("POST a batch with " + name, st, b, statuses)
for name, body, ctype, statuses in (
        ("an empty log", b"", "text/csv", (400,)),
        ("binary garbage", bytes(range(256)) * 64, "application/octet-stream", (422,)),
        ("a CSV with a NaN and 1e999", b"t,x\n0,nan\n1,1e999\n", "text/csv", (422,)),
        ("a 2 MB line without a newline", b"t," + b"x" * 2000000, "text/csv", (422,)),
        ("JSON as the media type", b"{}", "application/json", (415,)),
        ("a form as the media type", b"a=1", "multipart/form-data; boundary=x", (415,))):
    st, b = post_body(body, "/api/v1/uploads", ctype)
    expect("POST an upload of " + name, st, b, statuses)

# ---- query strings and paths ---------------------------------------------------------------------
for path, statuses in (("/api/v1/jobs?wait=1e308", (400,)), ("/api/v1/jobs?wait=nan", (400,)),
                       ("/api/v1/jobs?wait=-1", (400,)), ("/api/v1/jobs?limit=1000000000", (400,)),
                       ("/api/v1/jobs?limit=abc", (400,)), ("/api/v1/jobs?before=%27%20OR%201%3D1%20--", (400,)),
                       ("/api/v1/jobs?status=queued%27", (400,)), ("/api/v1/jobs?kind=" + "k" * 5000, (400,)),
                       ("/api/v1/jobs/../../../etc/passwd", (404,)), ("/api/v1/jobs/%00", (400,)),
                       ("/api/v1/jobs/" + "a" * 1000, (404,)), ("/api/v1/jobs/jX!/result", (404,)),
                       ("/api/v1/batches/b%2F..%2F..", (404,)), ("/" + "x" * 5000, (404, 414))):
    method = "POST" if "wait=" in path else "GET"
    st, b, _ = srv.json(method, path, axial() if method == "POST" else None)
    expect("%s %s" % (method, path[:60]), st, b if st != 414 else None, statuses)

# ---- broken HTTP --------------------------------------------------------------------------------
for name, data, statuses in (
        ("an unknown method", b"FROB /api/v1/jobs HTTP/1.1\r\nHost: x\r\n\r\n", (400, 405, 501)),
        ("a garbage request line", b"\x00\x01\x02 \xff\xfe HTTP/9.9\r\n\r\n", (0, 400, 505)),
        ("HTTP/1.1 without Host", b"GET /api/v1/health HTTP/1.1\r\n\r\n", (400,)),
        ("a negative Content-Length", b"POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Length: -5\r\n\r\n", (0, 400, 413)),
        ("a 30-digit Content-Length", b"POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
         b"Content-Length: 999999999999999999999999999999\r\n\r\n", (0, 400, 413)),
        ("a body declared over 1 MiB", b"POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
         b"Content-Length: 2000000\r\n\r\n{", (413,)),
        ("Content-Length and chunked at once", b"POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
         b"Content-Length: 4\r\nTransfer-Encoding: chunked\r\n\r\n0\r\n\r\n", (0, 400)),
        ("a bad chunk size", b"POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
         b"Transfer-Encoding: chunked\r\n\r\nzz\r\n{}\r\n0\r\n\r\n", (0, 400)),
        ("a 100 KB header", b"GET /api/v1/health HTTP/1.1\r\nHost: x\r\nX-A: " + b"a" * 100000 + b"\r\n\r\n", (0, 400, 413, 431)),
        ("5 000 headers", b"GET /api/v1/health HTTP/1.1\r\nHost: x\r\n" + b"X-A: b\r\n" * 5000 + b"\r\n", (0, 400, 413, 431)),
        ("a header without a colon", b"GET /api/v1/health HTTP/1.1\r\nHost: x\r\nNoColonHere\r\n\r\n", (0, 400))):
    st = raw(data)
    check("%s -> %s" % (name, "/".join(map(str, statuses))), st in statuses, st)
    check("  and the server still answers after it", alive())
st = srv.chunked_post(JOBS, "application/json", 3 << 20)
check("a chunked body past 1 MiB -> 413 or dropped", " 413 " in st or st.startswith("error") or st == "", st)
check("  and the server still answers after it", alive())

# ---- slow clients and many connections -----------------------------------------------------------
def slow_drip():
    """Sends a job body one byte every 0.1 s for 1.5 s, then the rest: MHD resets its
    timeout on each byte, so it is answered; meanwhile others must be served."""
    s = socket.create_connection(("127.0.0.1", srv.port), timeout=20)
    body = json.dumps(axial(length_m="5.55 m")).encode()
    s.sendall(b"POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
              b"Content-Length: %d\r\n\r\n" % len(body))
    for i in range(15):
        s.sendall(body[i:i + 1])
        time.sleep(0.1)
    s.sendall(body[15:])
    got = s.recv(4096)
    s.close()
    return got.split(b"\r\n", 1)[0]


res = {}
t = threading.Thread(target=lambda: res.update(drip=slow_drip()))
t.start()
time.sleep(0.3)
t0 = time.time()
served = alive()
check("while a body drips in byte by byte, other clients are served at once", served and time.time() - t0 < 2,
      time.time() - t0)
t.join(30)
check("the slow-drip body is answered in the end (201)", b" 201 " in res.get("drip", b""), res)

s = socket.create_connection(("127.0.0.1", srv.port), timeout=10)
s.sendall(b"POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 100\r\n\r\n{")
t0 = time.time()
try:
    got = s.recv(4096)
except OSError:
    got = b""
check("a body that stops coming is dropped after connection_timeout (2 s)", got == b"" or b" 408 " in got
      or b" 400 " in got, got[:80])
check("  within a few seconds", time.time() - t0 < 6, time.time() - t0)
s.close()

time.sleep(0.5)
held = []
for i in range(12):
    c = socket.create_connection(("127.0.0.1", srv.port), timeout=5)
    c.sendall(b"GET /api/v1/health HTTP/1.1\r\nHost: x\r\n")  # a slowloris head
    held.append(c)
refused = 0
for c in held:
    c.settimeout(0.3)
    try:
        refused += c.recv(13) == b"HTTP/1.1 503 "  # answered, not reset (issue 19)
    except socket.timeout:
        pass
    except OSError:
        pass
# connections of earlier checks may still count for a moment: at least the 4 past the limit
check("12 connections from one address with per_ip_limit = 8: at least 4 answered 503", 4 <= refused <= 6, refused)
for c in held:
    c.close()
time.sleep(0.2)
check("once they are gone the server answers again", alive())
check("a normal job still runs after all of this", srv.submit(axial(), wait=30)[1]["status"] == "succeeded")
rc = srv.stop()
check("the server stops cleanly (exit 0)", rc == 0, rc)
done()
