"""tests/http/test_limits.py: the server's limits and command line against the live binary:
queue full (503), per-IP connection limit, connection timeout, the config file and its
errors, --help, SIGINT."""
import os
import select
import signal
import socket
import subprocess
import sys
import tempfile
import time

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import BIN, Server, axial, heavy, check, done, is_error  # noqa: E402

tmp = tempfile.TemporaryDirectory(prefix="drilldyn-limits-")

# ---- the command line and the config file ----------------------------------------------------
p = subprocess.run([BIN, "--help"], capture_output=True, timeout=10)
check("--help prints the usage and exits 0", p.returncode == 0 and b"--listen HOST:PORT" in p.stdout, p)
for args, what in ((["--bogus"], "unknown argument"), (["--workers", "0"], "workers"),
                   (["--workers", "12abc"], "workers"), (["--listen", "nocolon"], "listen"),
                   (["--listen", "127.0.0.1:70000"], "listen"), (["--config", tmp.name + "/none.conf"], "cannot open"),
                   (["--data"], "needs a value")):
    p = subprocess.run([BIN] + args, capture_output=True, timeout=10)
    check("%s is refused with exit 2 and a message about %s" % (" ".join(args), what),
          p.returncode == 2 and what.encode() in p.stderr and not p.stdout, (p.returncode, p.stderr))
for body, what in (("queue_max = ten\n", "queue_max"), ("colour = red\n", "unknown option"),
                   ("workers\n", "expected key = value"), ("upload_max = 5T\n", "upload_max"),
                   ("config = other.conf\n", "cannot include")):
    cfg = tmp.name + "/bad.conf"
    with open(cfg, "w") as f:
        f.write("# a comment\n\n" + body)
    p = subprocess.run([BIN, "--config", cfg, "--data", tmp.name + "/never"], capture_output=True, timeout=10)
    check("config line %r is refused naming file:line and %s" % (body.strip(), what),
          p.returncode == 2 and b"bad.conf:3:" in p.stderr and what.encode() in p.stderr, (p.returncode, p.stderr))
check("a refused configuration creates no data directory", not os.path.exists(tmp.name + "/never"))

# ---- queue full: 503 -------------------------------------------------------------------------
srv = Server(data_dir=tmp.name + "/q", workers=1,
             config="queue_max = 2\nper_ip_limit = 4\nconnection_timeout = 1\nlisten = 10.1.2.3:9\n").start()
check("--listen on the command line wins over the config file", srv.port > 0)
statuses = []
for tag in range(50, 55):
    st, body, _ = srv.submit(heavy(tag))
    statuses.append(st)
    if st == 503:
        check("the queue-full answer is {error: queue_full}", is_error(body, "queue_full"), body)
        break
check("past queue_max queued jobs POST is 503", statuses[-1] == 503 and statuses.count(201) >= 2, statuses)
st, j, _ = srv.submit(heavy(50))
check("with the queue full, a request identical to a live job is still answered (200, cached)",
      st == 200 and j["cached"] is True, (st, j))
st, body, _ = srv.submit(axial())
check("and a new one is 503", st == 503 and is_error(body, "queue_full"), (st, body))
st, h, _ = srv.json("GET", "/api/v1/health")
check("health reports the queued jobs", st == 200 and h["queue"]["queued"] >= 2 and h["queue"]["max_queued"] == 2, h)

# ---- per-IP connection limit and connection timeout ------------------------------------------
time.sleep(1.5)  # connections of the requests above are gone (connection_timeout = 1)
held = []
for i in range(6):
    s = socket.create_connection(("127.0.0.1", srv.port), timeout=5)
    s.sendall(b"GET /api/v1/health HTTP/1.1\r\n")  # an unfinished request head
    held.append(s)
    time.sleep(0.02)
readable, _, _ = select.select(held, [], [], 0.5)


def refused_503(sock):
    """The server answered 503 with Retry-After and closed (issue 19: before, MHD's own
    per-IP limit reset the connection with no answer)."""
    got = b""
    try:
        sock.settimeout(3)
        while True:
            d = sock.recv(4096)
            if not d:
                break
            got += d
    except OSError:
        return False
    return got.startswith(b"HTTP/1.1 503 ") and b"\r\nRetry-After: " in got and b'"too_many_connections"' in got


refused = [s for s in held if s in readable and refused_503(s)]
check("with per_ip_limit = 4, of six connections from one address two are answered 503 with "
      "Retry-After at once, and closed",
      len(refused) == 2 and refused == held[4:], (len(refused), [held.index(s) for s in refused]))
for s in refused:
    s.close()
held = held[:4]
t = time.time()
closed = 0
for s in held:
    try:
        s.settimeout(5)
        closed += s.recv(4096) == b""
    except OSError:
        closed += 1
check("idle connections are dropped after connection_timeout = 1 s",
      closed == 4 and time.time() - t < 4, (closed, time.time() - t))
for s in held:
    s.close()
st, h, _ = srv.json("GET", "/api/v1/health")
check("after they are gone the address is served again", st == 200, st)
rc = srv.stop(signal.SIGINT)
check("SIGINT stops the server with status 0", rc == 0, rc)
lines = srv.log_text().splitlines()
bad = [ln for ln in lines if not (ln.startswith("ts=") and " event=" in ln)]
check("every log line is structured (ts=... event=...), MHD's own messages too",
      lines and not bad and any("event=http mhd=" in ln for ln in lines), bad[:3])
done()
