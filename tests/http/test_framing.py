"""tests/http/test_framing.py: HTTP framing (issue 19) with raw sockets. A request whose body
cannot be delimited without doubt (two Content-Length headers, a negative or garbage one,
Content-Length with Transfer-Encoding, a Transfer-Encoding other than chunked) is refused 400
at once and its connection closed, so nothing after it on the connection is taken for a
second request (request smuggling). NUL and control characters in the path, raw or
percent-encoded, are 400 (before, /index.html%00.js served index.html)."""
import json
import os
import re
import socket
import sys
import time

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import SLOW, Server, axial, check, done, is_error  # noqa: E402

srv = Server(workers=1).start()
SMUGGLED = b"GET /api/v1/health HTTP/1.1\r\nHost: x\r\n\r\n"


def exchange(data, within=5.0):
    """Sends data and reads until the server closes (or within seconds pass): (every
    status code answered, closed by the server, seconds until closed, the bytes)."""
    s = socket.create_connection(("127.0.0.1", srv.port), timeout=within * SLOW)
    t0 = time.time()
    got, closed = b"", False
    try:
        s.sendall(data)
        while True:
            d = s.recv(65536)
            if not d:
                closed = True
                break
            got += d
    except socket.timeout:
        pass
    except OSError:
        closed = True
    finally:
        s.close()
    codes = [int(m) for m in re.findall(rb"HTTP/1\.[01] (\d{3}) ", got)]
    return codes, closed, time.time() - t0, got


def post(headers, body):
    return (b"POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n" +
            b"".join(h + b"\r\n" for h in headers) + b"\r\n" + body)


job = json.dumps(axial()).encode()
chunked = b"%x\r\n" % len(job) + job + b"\r\n0\r\n\r\n"
for name, data, mhd_itself in (
        ("two different Content-Length", post([b"Content-Length: 5", b"Content-Length: %d" % len(job)], job), False),
        ("the same Content-Length twice", post([b"Content-Length: %d" % len(job)] * 2, job), False),
        ("Content-Length: -5", post([b"Content-Length: -5"], job), True),
        ("Content-Length: 12abc", post([b"Content-Length: 12abc"], job), True),
        ("Content-Length with Transfer-Encoding: chunked",
         post([b"Content-Length: %d" % len(job), b"Transfer-Encoding: chunked"], chunked), False),
        ("Transfer-Encoding: gzip, chunked", post([b"Transfer-Encoding: gzip, chunked"], chunked), False),
        ("Transfer-Encoding: identity", post([b"Transfer-Encoding: identity"], job), False),
        ("Transfer-Encoding twice", post([b"Transfer-Encoding: chunked", b"Transfer-Encoding: chunked"], chunked), False),
        ("a GET with Transfer-Encoding: identity",
         b"GET /api/v1/health HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: identity\r\n\r\n", False)):
    codes, closed, secs, got = exchange(data + SMUGGLED)
    check("%s -> 400 and the connection closed at once" % name,
          codes[:1] == [400] and closed and secs < 2.0 * SLOW, (codes, closed, secs, got[:200]))
    check("  and the bytes after it are not answered as a second request", 200 not in codes and 201 not in codes, codes)
    if not mhd_itself:
        body = got.split(b"\r\n\r\n", 1)[1] if b"\r\n\r\n" in got else b""
        try:
            ok = is_error(json.loads(body), "bad_request")
        except ValueError:
            ok = False
        check("  with drilldyn's JSON error and Connection: close", ok and b"\r\nConnection: close\r\n" in got, got[:300])

codes, closed, _, got = exchange(post([b"Transfer-Encoding: chunked", b"Connection: close"], chunked))
check("a plain chunked job is still accepted (201)", codes == [201], (codes, got[:200]))
codes, closed, _, got = exchange(post([b"Content-Length: %d" % len(job), b"Connection: close"], job))
check("and one Content-Length is still accepted (200, the same job)", codes == [200], (codes, got[:200]))
codes, _, _, _ = exchange(b"GET /api/v1/health HTTP/1.1\r\nHost: x\r\n\r\n" + SMUGGLED, within=1.0)
check("keep-alive still works: two requests on one connection are both answered", codes == [200, 200], codes)

# ---- NUL and control characters in the path -----------------------------------------------------
for path, want in (("/index.html%00.js", 400), ("/api/v1/health%00", 400), ("/api/v1/jobs/%00", 400),
                   ("/api/v1/health%0d%0aX-Injected:%201", 400), ("/api/v1/health%7f", 400),
                   ("/api/v1/jobs/abc%09", 400), ("/api/v1/jobs?kind=%00", 400),
                   ("/index.html", 200), ("/api/v1/jobs/abc%20def", 404), ("/api/v1/jobs?kind=a%09b", 200)):
    codes, _, _, got = exchange(("GET %s HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n" % path).encode())
    check("GET %s -> %d" % (path, want), codes == [want], (codes, got[:200]))
    if want == 400:
        check("  a JSON bad_request naming the path's problem", b'"bad_request"' in got and b"control character" in got, got[-200:])
codes, _, _, _ = exchange(b"GET /api/v1/\x01health HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
check("a raw control byte in the request line -> 400", codes == [400], codes)
st, _, _ = srv.json("GET", "/api/v1/health")
check("the server still answers after all of this", st == 200, st)
rc = srv.stop()
check("the server stops cleanly (exit 0)", rc == 0, rc)
done()
