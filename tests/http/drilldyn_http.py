"""tests/http/drilldyn_http.py: shared helpers of the HTTP tests (Python 3 standard library
only): start the real server on an ephemeral port with a temporary data directory, send
requests, print one TAP-like line per check."""
import atexit
import copy
import http.client
import json
import os
import select
import signal
import socket
import subprocess
import sys
import tempfile
import time

BIN = os.environ.get("DRILLDYN_BIN", "build/drilldyn")
# A sanitizer build runs several times slower: tests/run.sh sets this factor for it, and
# every wait on the server's progress is stretched by it (never the limits under test).
SLOW = max(1.0, float(os.environ.get("DRILLDYN_TEST_SLOW", "1")))

# The workhorse job: the modal.axial request of tests/cases/axial-string-table-3-1.json
# (thesis Table 3.1 string on the Fig. 3.1 hook), copied here so the tests carry it.
AXIAL = {
    "kind": "modal.axial",
    "model": {
        "material": {"youngs_modulus": "210 GPa", "shear_modulus": "81 GPa",
                     "density": "7800 kg/m3", "poisson_ratio": 0.3},
        "sections": [
            {"name": "s1", "length": "5 m", "outer_diameter": "12 in", "inner_diameter": "2.8 in"},
            {"name": "s2", "length": "5 m", "outer_diameter": "8 in", "inner_diameter": "2.8 in"},
            {"name": "s3", "length": "200 m", "outer_diameter": "5 in", "inner_diameter": "2.8 in"},
            {"name": "s4", "length": "200 m", "outer_diameter": "6 in", "inner_diameter": "2.8 in"},
            {"name": "s5", "length": "50 m", "outer_diameter": "8 in", "inner_diameter": "2.8 in"},
            {"name": "s6", "length": "40 m", "outer_diameter": "9 in", "inner_diameter": "2.8 in"},
            {"name": "s7", "length": "30 m", "outer_diameter": "11 in", "inner_diameter": "2.8 in"},
        ],
        "top": {"axial": {"mass": "23765 kg", "stiffness": "1e7 N/m", "damping": "40000 N*s/m"}},
        "bit": {"axial": "free"},
    },
    "params": {"modes": 7, "max_frequency": "30 Hz"},
}

# Thesis Table 3.2, IDSM column, with mode 5 corrected (see the case file's note).
AXIAL_HZ = [1.194, 3.615, 7.293, 12.843, 17.466, 22.394, 26.701]

failures = 0


def check(name, cond, detail=""):
    """Prints ok/not ok for one check; returns cond."""
    global failures
    if cond:
        print("ok - " + name, flush=True)
    else:
        failures += 1
        print("not ok - " + name + (": " + str(detail) if detail else ""), flush=True)
    return bool(cond)


servers = []


@atexit.register
def _kill_leftovers():
    """A test that dies of an exception must not leave its servers running."""
    for srv in servers:
        if srv.proc and srv.proc.poll() is None:
            srv.proc.kill()
            srv.proc.wait()


def done():
    """Exits 1 when a check failed, after copying the servers' logs to stderr."""
    if failures:
        for srv in servers:
            try:
                sys.stderr.write("# --- server log %s ---\n%s\n" % (srv.log_path, srv.log_text()[-20000:]))
            except (OSError, TypeError):
                pass
    sys.exit(1 if failures else 0)


def axial(length_m=None, **params):
    """A copy of the workhorse request; length_m changes the first section (a distinct
    request, so a distinct job), params are merged into params."""
    r = copy.deepcopy(AXIAL)
    if length_m is not None:
        r["model"]["sections"][0]["length"] = length_m
    r["params"].update(params)
    return r


def heavy(tag):
    """A distinct request that runs for about a second or more: 2000 sections, 200 modes
    of 1000 shape points each (the api's largest); tag (an int) varies one length."""
    secs = []
    for i in range(2000):
        secs.append({"name": "s%d" % i, "length": "%.6g m" % (9.0 + (i % 3) + (tag * 1e-3 if i == 0 else 0)),
                     "outer_diameter": "%d in" % (5 + i % 4), "inner_diameter": "2.8 in"})
    r = copy.deepcopy(AXIAL)
    r["model"]["sections"] = secs
    r["params"] = {"modes": 200, "shape_points": 1000, "max_frequency": "1000 Hz"}
    return r


class Server:
    """The real server on 127.0.0.1:0 over data_dir (a new temporary one by default)."""

    def __init__(self, data_dir=None, workers=None, config=None, extra=None):
        self.tmp = None
        if data_dir is None:
            self.tmp = tempfile.TemporaryDirectory(prefix="drilldyn-http-")
            data_dir = self.tmp.name + "/data"
        self.data_dir = data_dir
        self.workers = workers
        self.config = config
        self.extra = extra or []
        self.proc = None
        self.port = None
        self.log_path = None
        servers.append(self)

    def start(self, timeout=15):
        args = [BIN, "--listen", "127.0.0.1:0", "--data", self.data_dir]
        if self.workers:
            args += ["--workers", str(self.workers)]
        if self.config:
            cfg = os.path.join(os.path.dirname(self.data_dir.rstrip("/")) or ".",
                               "drilldyn-%d.conf" % os.getpid())
            with open(cfg, "w") as f:
                f.write(self.config)
            args += ["--config", cfg]
        args += self.extra
        self.log_path = os.path.join(os.path.dirname(self.data_dir.rstrip("/")) or ".",
                                     "server-%d.log" % os.getpid())
        self.log = open(self.log_path, "ab")
        self.proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=self.log)
        line = b""
        end = time.time() + timeout * SLOW
        while not line.endswith(b"\n") and time.time() < end:
            r, _, _ = select.select([self.proc.stdout], [], [], 0.2)
            if r:
                ch = os.read(self.proc.stdout.fileno(), 1)
                if not ch:
                    break
                line += ch
        self.first_line = line.decode(errors="replace").strip()
        if not self.first_line.startswith("listening on http://127.0.0.1:"):
            raise RuntimeError("server did not start: %r (log %s)" % (self.first_line, self.log_path))
        self.port = int(self.first_line.rsplit(":", 1)[1])
        return self

    def stop(self, sig=signal.SIGTERM, timeout=30):
        """Sends sig and waits; returns the exit status (None when it did not exit)."""
        if not self.proc:
            return None
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            rc = self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            rc = None
        self.proc.stdout.close()
        self.log.close()
        self.proc = None
        # a sanitizer build (make SANITIZE=address,undefined) reports into the log
        reports = [ln for ln in self.log_text().splitlines()
                   if "Sanitizer" in ln or "runtime error:" in ln]
        check("the server log has no sanitizer report", not reports, reports[:3])
        return rc

    def kill9(self):
        return self.stop(signal.SIGKILL)

    def children(self):
        """Pids of the server's child processes (the running jobs)."""
        pid = self.proc.pid
        out = []
        for t in os.listdir("/proc/%d/task" % pid):
            try:
                with open("/proc/%d/task/%s/children" % (pid, t)) as f:
                    out += [int(x) for x in f.read().split()]
            except OSError:
                pass
        return out

    def wait_children(self, timeout=10):
        """The children once there is one (a job is marked running just before its
        worker is forked), or [] after timeout."""
        end = time.time() + timeout * SLOW
        while time.time() < end:
            kids = self.children()
            if kids:
                return kids
            time.sleep(0.02)
        return []

    def log_text(self):
        with open(self.log_path, "rb") as f:
            return f.read().decode(errors="replace")

    def request(self, method, path, body=None, headers=None, timeout=70):
        """(status, headers dict with lower-case names, body bytes). A dict body is sent
        as JSON with Content-Type application/json unless headers say otherwise."""
        h = dict(headers or {})
        if isinstance(body, (dict, list)):
            body = json.dumps(body).encode()
            h.setdefault("Content-Type", "application/json")
        elif isinstance(body, str):
            body = body.encode()
        c = http.client.HTTPConnection("127.0.0.1", self.port, timeout=timeout)
        try:
            c.request(method, path, body=body, headers=h)
            r = c.getresponse()
            data = r.read()
            return r.status, {k.lower(): v for k, v in r.getheaders()}, data
        finally:
            c.close()

    def raw_head_only(self, method, path, headers):
        """Sends only the request head (a body is declared but not sent) and returns the
        status line of the answer: a server that checks Content-Length answers at once."""
        s = socket.create_connection(("127.0.0.1", self.port), timeout=20)
        try:
            head = "%s %s HTTP/1.1\r\nHost: x\r\n" % (method, path)
            head += "".join("%s: %s\r\n" % kv for kv in headers.items()) + "\r\n"
            s.sendall(head.encode())
            data = b""
            while b"\r\n\r\n" not in data:
                d = s.recv(4096)
                if not d:
                    break
                data += d
            return data.split(b"\r\n", 1)[0].decode(errors="replace"), data
        except OSError as e:
            return "error: %s" % e, b""
        finally:
            s.close()

    def chunked_post(self, path, ctype, total, chunk=65536, fill=b" "):
        """POSTs total bytes chunked (no Content-Length); returns the status line, or the
        error when the server dropped the connection."""
        s = socket.create_connection(("127.0.0.1", self.port), timeout=20)
        try:
            s.sendall(("POST %s HTTP/1.1\r\nHost: x\r\nContent-Type: %s\r\n"
                       "Transfer-Encoding: chunked\r\n\r\n" % (path, ctype)).encode())
            sent = 0
            try:
                while sent < total:
                    n = min(chunk, total - sent)
                    s.sendall(b"%x\r\n" % n + fill * n + b"\r\n")
                    sent += n
                s.sendall(b"0\r\n\r\n")
            except OSError:
                pass
            data = b""
            while b"\r\n\r\n" not in data:
                d = s.recv(4096)
                if not d:
                    break
                data += d
            return data.split(b"\r\n", 1)[0].decode(errors="replace")
        except OSError as e:
            return "error: %s" % e
        finally:
            s.close()

    def json(self, method, path, body=None, headers=None, timeout=70):
        """(status, parsed JSON or None, headers)."""
        st, hd, data = self.request(method, path, body, headers, timeout)
        try:
            return st, json.loads(data), hd
        except ValueError:
            return st, None, hd

    def submit(self, req, wait=None):
        path = "/api/v1/jobs" + ("?wait=%g" % wait if wait is not None else "")
        return self.json("POST", path, req)

    def wait_job(self, job_id, states=("succeeded", "failed", "cancelled"), timeout=60):
        """Polls until the job is in one of states; returns the last job seen."""
        end = time.time() + timeout * SLOW
        j = None
        while time.time() < end:
            st, j, _ = self.json("GET", "/api/v1/jobs/" + job_id)
            if st == 200 and j["status"] in states:
                return j
            time.sleep(0.05)
        return j


def is_error(body, code=None, path=None):
    """body is {"error":{"code","message",...}} (with that code and path when given)."""
    if not isinstance(body, dict) or set(body) != {"error"}:
        return False
    e = body["error"]
    if not isinstance(e, dict) or not isinstance(e.get("code"), str) or not isinstance(e.get("message"), str):
        return False
    if code is not None and e["code"] != code:
        return False
    if path is not None and e.get("path") != path:
        return False
    return True
