#!/usr/bin/env python3
"""bench/bench_result_http.py: cached GET of a result against nginx serving the same bytes as a
static file (issue 18: target >= 0.9x nginx at 64 connections), both measured in this run by the
same C load generator (build/bench/bench_get: keep-alive connections, one request in flight
each). Also the revalidation (If-None-Match -> 304) rate of both. nginx runs with its defaults
(worker_processes auto, access log on, to a file), on this machine's cores like drilldyn (its
default 4 HTTP threads; per_ip_limit raised past the bench's connections, all from one address).
nginx comes from mk/nginx.sh (Debian's package unpacked into build/, never installed as a
service); without it only drilldyn's rates are printed.
Environment: DRILLDYN_BIN (default build/drilldyn), BENCH_GET_SECONDS (default 2), BENCH_GET_ROUNDS (default 3),
BENCH_GET_CONNECTIONS (default 64)."""
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import time

sys.dont_write_bytecode = True
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests", "http"))
from drilldyn_http import Server, axial  # noqa: E402

BIN = os.environ.get("DRILLDYN_BIN", "build/drilldyn")
GET = os.path.join(os.path.dirname(BIN) or ".", "bench", "bench_get")
SECS = float(os.environ.get("BENCH_GET_SECONDS", "2"))
ROUNDS = int(os.environ.get("BENCH_GET_ROUNDS", "3"))
CONNS = int(os.environ.get("BENCH_GET_CONNECTIONS", "64"))


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    p = s.getsockname()[1]
    s.close()
    return p


def load(port, path, inm=None):
    """(requests/s, the generator's line)."""
    args = [GET, "127.0.0.1", str(port), path, str(CONNS), str(SECS)] + ([inm] if inm else [])
    out = subprocess.run(args, capture_output=True, text=True, timeout=SECS + 60).stdout.strip()
    m = re.search(r"rate ([0-9.]+)", out)
    return (float(m.group(1)) if m else 0.0), out


def nginx_bin():
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
    r = subprocess.run(["sh", os.path.join(root, "mk", "nginx.sh"),
                        os.path.dirname(os.environ.get("DRILLDYN_BIN", "build/drilldyn")) or "build"],
                       stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, cwd=root)
    p = r.stdout.decode().strip()
    return p if r.returncode == 0 and os.access(p, os.X_OK) else None


def start_nginx(tmp, body, etag_name):
    ng = nginx_bin()
    if not ng:
        return None, None
    www = os.path.join(tmp, "www")
    os.makedirs(www)
    with open(os.path.join(www, etag_name), "wb") as f:
        f.write(body)
    for d in (tmp, www):
        os.chmod(d, 0o755)
    os.chmod(os.path.join(www, etag_name), 0o644)
    port = free_port()
    conf = os.path.join(tmp, "nginx.conf")
    with open(conf, "w") as f:
        f.write("""worker_processes auto;
daemon off;
pid %(t)s/nginx.pid;
error_log %(t)s/error.log;
events { worker_connections 1024; }
http {
  access_log %(t)s/access.log;
  client_body_temp_path %(t)s/cb; proxy_temp_path %(t)s/px; fastcgi_temp_path %(t)s/fc;
  uwsgi_temp_path %(t)s/uw; scgi_temp_path %(t)s/sc;
  keepalive_requests 1000000;
  server { listen 127.0.0.1:%(p)d; root %(w)s; default_type application/json; }
}
""" % {"t": tmp, "p": port, "w": www})
    p = subprocess.Popen([ng, "-c", conf, "-e", os.path.join(tmp, "error.log")], stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL)
    end = time.time() + 10
    while time.time() < end:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=1).close()
            return p, port
        except OSError:
            time.sleep(0.05)
    p.kill()
    return None, None


def main():
    if not (os.access(BIN, os.X_OK) and os.access(GET, os.X_OK)):
        print("bench_result_http: %s or %s not built" % (BIN, GET))
        return 0
    tmp = tempfile.mkdtemp(prefix="drilldyn-bench-get-")
    # one client address with CONNS keep-alive connections: per_ip_limit (32 by default) counts
    # an idle keep-alive connection as one sending its head (guard.c), and answers the ones
    # past it 503 with Retry-After; the bench is one client, so it is raised past CONNS
    srv = Server(workers=1, config="per_ip_limit = %d\n" % (2 * CONNS)).start()
    ng = None
    try:
        st, j, _ = srv.submit(axial(), wait=60)
        path = "/api/v1/jobs/%s/result" % j["id"]
        st, h, body = srv.request("GET", path)
        tag = h.get("etag")
        print("cached GET of a result (%d bytes), %d connections, %d interleaved rounds of %.0f s, "
              "the best of each (the machine's load moves single runs):" % (len(body), CONNS, ROUNDS, SECS))
        ng, nport = start_nginx(tmp, body, "result.json")
        ntag = None
        if ng:
            import http.client
            c = http.client.HTTPConnection("127.0.0.1", nport, timeout=10)
            c.request("GET", "/result.json")
            r = c.getresponse()
            r.read()
            ntag = r.getheader("ETag")
            c.close()
        best = {}
        lines = {}
        for _ in range(ROUNDS):
            runs = [("drilldyn 200", srv.port, path, None), ("drilldyn 304", srv.port, path, tag)]
            if ng:
                runs += [("nginx 200", nport, "/result.json", None), ("nginx 304", nport, "/result.json", ntag)]
            for name, port, p, inm in runs:
                rate, line = load(port, p, inm)
                if rate >= best.get(name, -1):
                    best[name], lines[name] = rate, line
        for name in sorted(best):
            print("  %-14s %9.0f req/s   (%s)" % (name + ":", best[name], lines[name]))
        if not ng:
            print("  nginx: not installed; no baseline (make bench installs nginx-light when it can)")
            return 0
        print("  ratio drilldyn / nginx: 200 %.2f, 304 %.2f (target >= 0.9)"
              % (best["drilldyn 200"] / max(best["nginx 200"], 1), best["drilldyn 304"] / max(best["nginx 304"], 1)))
    finally:
        if ng:
            ng.terminate()
            try:
                ng.wait(10)
            except subprocess.TimeoutExpired:
                ng.kill()
        srv.stop()
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
