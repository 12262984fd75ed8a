"""tests/http/test_slowloris.py: connection hygiene (issue 19) against the live server. 300
slow connections from 30 loopback addresses (127.0.0.x) must not keep a normal client from
being served within a second, under the default limits and with connection_limit below 300;
the head and body deadlines and the minimum body rate close the slow ones; a connection over
per_ip_limit is answered 503 with Retry-After (not reset); a suspended ?wait holds no slot of
per_ip_limit and waits have their own caps; behind trusted_proxies the per-client limits
(connections, failed keys) use X-Forwarded-For, from the proxy only."""
import json
import os
import select
import socket
import sys
import threading
import time

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import SLOW, Server, check, done, heavy, is_error  # noqa: E402


def connect(srv, src="127.0.0.1", timeout=10):
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    s.settimeout(timeout)
    s.bind((src, 0))
    s.connect(("127.0.0.1", srv.port))
    return s


def read_answer(s):
    """(status, headers dict lower-case, body bytes) of one answer, or (0, {}, b"") when the
    connection ended without one."""
    data = b""
    try:
        while b"\r\n\r\n" not in data:
            d = s.recv(65536)
            if not d:
                return 0, {}, b""
            data += d
        head, body = data.split(b"\r\n\r\n", 1)
        lines = head.decode(errors="replace").split("\r\n")
        hd = {}
        for ln in lines[1:]:
            k, _, v = ln.partition(":")
            hd[k.strip().lower()] = v.strip()
        n = int(hd.get("content-length", "0"))
        while len(body) < n:
            d = s.recv(65536)
            if not d:
                break
            body += d
        return int(lines[0].split()[1]), hd, body
    except (OSError, ValueError, IndexError):
        return 0, {}, b""


def get(srv, path, src="127.0.0.1", headers=None):
    """One GET over a fresh connection from src: (status, headers, parsed body or None)."""
    s = connect(srv, src)
    try:
        h = "".join("%s: %s\r\n" % kv for kv in (headers or {}).items())
        s.sendall(("GET %s HTTP/1.1\r\nHost: x\r\n%sConnection: close\r\n\r\n" % (path, h)).encode())
        st, hd, body = read_answer(s)
    finally:
        s.close()
    try:
        return st, hd, json.loads(body)
    except ValueError:
        return st, hd, None


def closed_at(socks, t0, within):
    """For each socket, the seconds from t0 until the server ended it (None: still open
    after within seconds), while the test keeps sending one header line a second."""
    out = [None] * len(socks)
    last = 0
    while time.time() - t0 < within and None in out:
        if time.time() - last > 1.0:
            last = time.time()
            for s, x in zip(socks, out):
                if x is None:
                    try:
                        s.sendall(b"X-More: 1\r\n")
                    except OSError:
                        pass
        live = [s for s, x in zip(socks, out) if x is None]
        r, _, _ = select.select(live, [], [], 0.1)
        for s in r:
            try:
                d = s.recv(4096)
            except OSError:
                d = b""
            if d == b"":
                out[socks.index(s)] = time.time() - t0
    return out


class Slowloris:
    """n connections from nsrc addresses 127.0.0.(base..), each sending one header line
    every period seconds and never finishing its head."""

    def __init__(self, srv, n, nsrc, base, period):
        self.socks, self.stop, self.period = [], False, period
        for i in range(n):
            try:
                s = connect(srv, "127.0.0.%d" % (base + i % nsrc), timeout=5)
                s.sendall(b"GET /api/v1/health HTTP/1.1\r\nHost: x\r\n")
                self.socks.append(s)
            except OSError:
                pass
        self.t = threading.Thread(target=self.drip, daemon=True)
        self.t.start()

    def drip(self):
        i = 0
        while not self.stop:
            time.sleep(self.period)
            for s in list(self.socks):
                try:
                    s.sendall(b"X-Slow-%d: 1\r\n" % i)
                except OSError:
                    pass
            i += 1

    def open_count(self):
        """Connections the server has not ended."""
        n = 0
        for s in self.socks:
            s.setblocking(False)
            try:
                s.recv(4096, socket.MSG_PEEK)  # the end, a reset or a 503: not held
            except BlockingIOError:
                n += 1
            except OSError:
                pass
        return n

    def close(self):
        self.stop = True
        self.t.join(5)
        for s in self.socks:
            s.close()


def normal_clients(srv, tries=5, src="127.0.0.200"):
    """The worst time of tries health requests from a fresh address, and their statuses."""
    worst, sts = 0.0, []
    for _ in range(tries):
        t0 = time.time()
        st, _, _ = get(srv, "/api/v1/health", src)
        worst = max(worst, time.time() - t0)
        sts.append(st)
    return worst, sts


# ---- 300 slow connections under the default limits ----------------------------------------------
srv = Server(workers=1).start()
slow = Slowloris(srv, 300, 30, 10, 2.0)
time.sleep(1.0)
worst, sts = normal_clients(srv)
check("300 slowloris connections from 30 addresses are all held (default limits)",
      slow.open_count() >= 295, slow.open_count())
check("  and meanwhile a normal client is served within a second, every time",
      all(st == 200 for st in sts) and worst < 1.0 * SLOW, (sts, worst))
slow.close()
srv.stop()

# ---- connection_limit below 300: the slowest heads make room; deadlines; 503 at accept ----------
srv = Server(workers=1, config="connection_limit = 100\nper_ip_limit = 4\nheader_timeout = 3\n"
             "body_timeout = 9\nbody_min_rate = 100\n").start()
slow = Slowloris(srv, 300, 75, 10, 1.0)
# the 300 arrive at once: MHD takes connection_limit + 64 of them, the kernel's backlog
# holds the rest until the sweep has closed the slowest; wait until that has settled
end = time.time() + 5 * SLOW
time.sleep(1.0)
while slow.open_count() > 100 + 32 and time.time() < end:
    time.sleep(0.2)
time.sleep(0.6)  # the held ones are past SRV_EVICT_MIN_AGE_S: a new client may evict one
worst, sts = normal_clients(srv)
check("connection_limit = 100 and 300 slowloris connections: a normal client is still served within a second",
      all(st == 200 for st in sts) and worst < 1.0 * SLOW, (sts, worst))
check("  the server holds about connection_limit of them (with half of the spare of 64)",
      50 <= slow.open_count() <= 100 + 32, slow.open_count())
slow.close()
time.sleep(0.5)

held = [connect(srv, "127.0.0.50") for _ in range(4)]
t_held = time.time()
for s in held:
    s.sendall(b"GET /api/v1/health HTTP/1.1\r\nHost: x\r\n")
time.sleep(0.2)
st, hd, body = get(srv, "/api/v1/health", "127.0.0.50")
check("a 5th connection from an address with 4 heads pending (per_ip_limit = 4) is answered 503",
      st == 503 and is_error(body, "too_many_connections"), (st, body))
check("  with Retry-After and Connection: close", hd.get("retry-after", "").isdigit()
      and hd.get("connection") == "close", hd)
st, _, _ = get(srv, "/api/v1/health", "127.0.0.51")
check("  while another address is served", st == 200, st)
t = closed_at(held, t_held, 8 * SLOW)
check("heads unfinished for header_timeout = 3 s are closed after about 3 s (although they keep sending)",
      all(x is not None and 2.9 < x < 4.5 * SLOW for x in t), t)
for s in held:
    s.close()
st, _, _ = get(srv, "/api/v1/health", "127.0.0.50")
check("  and then the address is served again", st == 200, st)


def drip_body(srv, src, rate, total):
    """A POST whose body comes at rate bytes/s; the seconds until the server ended it."""
    s = connect(srv, src, timeout=30)
    s.sendall(b"POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
              b"Content-Length: %d\r\n\r\n" % total)
    t0 = time.time()
    step = max(1, rate // 10)
    try:
        for _ in range(total // step):
            s.sendall(b" " * step)
            time.sleep(0.1)
            s.setblocking(False)
            try:
                if s.recv(4096, socket.MSG_PEEK) == b"":
                    break
            except BlockingIOError:
                pass
            s.setblocking(True)
    except OSError:
        pass
    dt = time.time() - t0
    s.close()
    return dt


res = {}
ta = threading.Thread(target=lambda: res.update(rate=drip_body(srv, "127.0.0.52", 10, 1000)))
tb = threading.Thread(target=lambda: res.update(deadline=drip_body(srv, "127.0.0.53", 300, 30000)))
ta.start()
tb.start()
ta.join(40)
tb.join(40)
check("a body at 10 B/s (body_min_rate = 100) is closed soon after the 5 s grace",
      5.0 < res.get("rate", 0) < 9.0 * SLOW, res)
check("a body at 300 B/s that takes longer than body_timeout = 9 s is closed at about 9 s",
      8.5 < res.get("deadline", 0) < 12.0 * SLOW, res)
log = srv.log_text()
check("the log names why each was closed", all("closed=%s" % w in log for w in
      ("header_timeout", "body_min_rate", "body_timeout", "evicted")), [w for w in
      ("header_timeout", "body_min_rate", "body_timeout", "evicted") if "closed=%s" % w not in log])
srv.stop()

# ---- waits: no per_ip slot, their own caps ------------------------------------------------------
srv = Server(workers=1, config="per_ip_limit = 4\nwait_per_ip_limit = 8\nwait_limit = 10\n").start()
ids = [srv.submit(heavy(900 + i))[1]["id"] for i in range(6)]  # one worker: the last runs in 5 s or more
target = ids[-1]


def wait_on(src, secs, out):
    out.append(get(srv, "/api/v1/jobs/%s?wait=%g" % (target, secs), src))


waits = []
threads = [threading.Thread(target=wait_on, args=("127.0.0.60", 3, waits)) for _ in range(6)]
for th in threads:
    th.start()
time.sleep(0.5)
st, _, _ = get(srv, "/api/v1/health", "127.0.0.60")
check("with 6 waits suspended from one address (per_ip_limit = 4) it is still served", st == 200, st)
more = []
threads2 = [threading.Thread(target=wait_on, args=("127.0.0.60", 3, more)) for _ in range(3)]
for th in threads2:
    th.start()
time.sleep(0.5)
other = []
threads3 = [threading.Thread(target=wait_on, args=("127.0.0.61", 3, other)) for _ in range(3)]
for th in threads3:
    th.start()
for th in threads + threads2 + threads3:
    th.join(20)
over = [w for w in more if w[0] == 503]
check("waits past wait_per_ip_limit = 8 are 503 too_many_waits with Retry-After",
      len(over) == 1 and is_error(over[0][2], "too_many_waits", "wait") and over[0][1].get("retry-after"),
      [(w[0], w[2]) for w in more])
check("and past wait_limit = 10 in total, from any address", sorted(w[0] for w in other) == [200, 200, 503],
      [w[0] for w in other])
check("the 6 first waits were answered 200 when their time ran out", [w[0] for w in waits] == [200] * 6,
      [w[0] for w in waits])
st, _, _ = get(srv, "/api/v1/jobs/%s?wait=0.2" % target, "127.0.0.60")
check("once they are over the address may wait again", st == 200, st)
srv.stop()

# ---- trusted_proxies and X-Forwarded-For --------------------------------------------------------
srv = Server(workers=1, config="auth = on\ntrusted_proxies = 127.0.0.70, 10.0.0.0/8\nper_ip_limit = 2\n").start()


def via(src, xff, path="/api/v1/health", key=None):
    h = {"X-Forwarded-For": xff} if xff else {}
    if key:
        h["Authorization"] = "Bearer " + key
    return get(srv, path, src, h)


get(srv, "/api/v1/health", "127.0.0.70", {"X-Forwarded-For": "198.51.100.7, 203.0.113.5, 10.1.2.3"})
get(srv, "/api/v1/health", "127.0.0.71", {"X-Forwarded-For": "203.0.113.9"})
time.sleep(0.2)
log = srv.log_text()
check("from a trusted proxy the client is the rightmost untrusted X-Forwarded-For address",
      'path="/api/v1/health" status=200' in log and "addr=203.0.113.5" in log, log[-600:])
check("from any other peer X-Forwarded-For is ignored", "addr=127.0.0.71" in log and "addr=203.0.113.9" not in log)

# per-client connections behind the proxy: two bodies pending for one client fill its slots
pend = []
for _ in range(2):
    s = connect(srv, "127.0.0.70")
    s.sendall(b"GET /api/v1/health HTTP/1.1\r\nHost: x\r\nX-Forwarded-For: 203.0.113.5\r\n"
              b"Content-Length: 100\r\n\r\n{")  # a body still coming (a route without a key)
    pend.append(s)
time.sleep(0.3)
st, hd, body = via("127.0.0.70", "203.0.113.5")
check("behind the proxy a client with per_ip_limit = 2 requests pending gets 503 too_many_connections",
      st == 503 and is_error(body, "too_many_connections") and hd.get("retry-after"), (st, body))
st, _, _ = via("127.0.0.70", "203.0.113.6")
check("  while another client of the same proxy is served", st == 200, st)
for s in pend:
    s.close()

# failed keys: throttled per client address
sts = [via("127.0.0.70", "203.0.113.20", "/api/v1/jobs", key="wrong-%d" % i)[0] for i in range(20)]
st, hd, body = via("127.0.0.70", "203.0.113.20", "/api/v1/jobs", key="wrong-x")
check("20 wrong keys are 401, then the client is throttled: 429 auth_throttled with Retry-After",
      sts == [401] * 20 and st == 429 and is_error(body, "auth_throttled") and 0 < int(hd.get("retry-after", "0")) <= 60,
      (sts[-3:], st, body, hd.get("retry-after")))
st, _, _ = via("127.0.0.70", "203.0.113.21", "/api/v1/jobs", key="wrong-y")
check("  another client of the same proxy is not (401)", st == 401, st)
st, _, _ = via("127.0.0.71", "203.0.113.20", "/api/v1/jobs", key="wrong-z")
check("  nor a peer that only claims the throttled address in X-Forwarded-For", st == 401, st)
st, _, _ = via("127.0.0.70", "203.0.113.20", "/api/v1/health")
check("  and routes without a key still answer the throttled client", st == 200, st)
srv.stop()
done()
