#!/usr/bin/env python3
"""bench/pool_bench.py (make bench): the job overhead of the worker pool (issue 12) against a
live server, every figure from this run: a 2000-case CSV sweep of the Table 3.1 modal.axial
string (one section length varied) in jobs/s; single uncached jobs answered by
POST ...?wait=30 (median ms), set against the two durable commits they need (the disk's
fsync, measured here in the same directory) and against a cache hit; interactive jobs
submitted during a sweep; and per kind the overhead (end to end minus the job process's
own api_job_run time, read from the server's log)."""
import http.client, json, os, re, shutil, statistics, subprocess, sys, tempfile, threading, time

BIN = os.environ.get('DRILLDYN_BIN', 'build/drilldyn')
CASES = int(os.environ.get('BENCH_SWEEP_CASES', '2000'))
SINGLES = int(os.environ.get('BENCH_SINGLES', '60'))
PER_KIND = int(os.environ.get('BENCH_PER_KIND', '15'))

AXIAL = {
    "kind": "modal.axial",
    "model": {
        "material": {"youngs_modulus": "210 GPa", "shear_modulus": "81 GPa", "density": "7800 kg/m3",
                     "poisson_ratio": 0.3},
        "sections": [{"length": l, "outer_diameter": d, "inner_diameter": "2.8 in"} for l, d in
                     (("5 m", "12 in"), ("5 m", "8 in"), ("200 m", "5 in"), ("200 m", "6 in"),
                      ("50 m", "8 in"), ("40 m", "9 in"), ("30 m", "11 in"))],
        "top": {"axial": {"mass": "23765 kg", "stiffness": "1e7 N/m", "damping": "40000 N*s/m"}},
        "bit": {"axial": "free"}},
    "params": {"modes": 7, "max_frequency": "30 Hz"}}


class Client:
    def __init__(self, port):
        self.c = http.client.HTTPConnection('127.0.0.1', port, timeout=120)

    def call(self, method, path, body=None):
        data = json.dumps(body).encode() if body is not None else None
        self.c.request(method, path, body=data, headers={'Content-Type': 'application/json'} if data else {})
        r = self.c.getresponse()
        return r.status, json.loads(r.read() or b'null')


def fsync_ms(directory, n=30):
    """Median of n fsyncs of a 4 KiB append in the data directory: the floor of one durable commit."""
    path = os.path.join(directory, 'fsync-probe')
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o600)
    ts = []
    try:
        for _ in range(n):
            os.write(fd, b'\0' * 4096)
            t = time.perf_counter()
            os.fsync(fd)
            ts.append(time.perf_counter() - t)
    finally:
        os.close(fd)
        os.unlink(path)
    return 1e3 * statistics.median(ts)


def axial_with(length_m):
    r = json.loads(json.dumps(AXIAL))
    r["model"]["sections"][2]["length"] = "%.6f m" % length_m
    return r


def timed_wait(cl, req):
    t = time.perf_counter()
    st, j = cl.call('POST', '/api/v1/jobs?wait=30', req)
    return time.perf_counter() - t, st, j


def sweep(cl, port, cases, tag):
    """Submits a CSV sweep and waits for it; returns (submit s, total s, interactive latencies)."""
    rows = "\n".join("%.6f m" % (150 + tag + 1e-3 * i) for i in range(cases))
    body = {"base": AXIAL, "sweep_csv": "model.sections[2].length\n" + rows}
    inter, stop = [], []

    def interactive():
        ic = Client(port)
        k = 0
        while not stop:
            dt, st, j = timed_wait(ic, axial_with(300 + tag + 1e-3 * k))
            if st in (200, 201) and j.get('status') == 'succeeded':
                inter.append(dt)
            k += 1
            time.sleep(0.02)

    t0 = time.perf_counter()
    st, b = cl.call('POST', '/api/v1/batches', body)
    t_sub = time.perf_counter() - t0
    if st != 201:
        raise SystemExit('sweep refused: %s %s' % (st, b))
    th = threading.Thread(target=interactive)
    th.start()
    while True:
        st, h = cl.call('GET', '/api/v1/health')
        q = h.get('queue', {})
        if q.get('queued', 1) == 0 and q.get('running', 1) == 0:
            break
        time.sleep(0.01)
    t_all = time.perf_counter() - t0
    stop.append(1)
    th.join()
    st, b = cl.call('GET', '/api/v1/batches/' + b['id'])
    if b['counts'].get('succeeded') != cases:
        raise SystemExit('sweep did not succeed: %s' % b['counts'])
    return t_sub, t_all, inter


def varied(example, k):
    """The kind's example request made distinct by its first section's length (None when
    the request has no sections or needs an upload)."""
    r = json.loads(json.dumps(example))
    if 'upload' in json.dumps(r.get('params', {})):
        return None
    secs = r.get('model', {}).get('sections')
    if not secs or 'length' not in secs[0]:
        return None
    v = secs[0]['length']
    num = float(v.split()[0]) if isinstance(v, str) else float(v)
    unit = v.split()[1] if isinstance(v, str) and len(v.split()) > 1 else 'm'
    secs[0]['length'] = "%.9g %s" % (num * (1 + 1e-6 * (k + 1)), unit)
    return r


def per_kind(cl, log_path):
    st, kinds = cl.call('GET', '/api/v1/kinds')
    samples = {}
    for k in kinds['kinds']:
        ids = []
        for i in range(PER_KIND):
            req = varied(k['example'], i)
            if req is None:
                break
            dt, st, j = timed_wait(cl, req)
            if st == 201 and j.get('status') == 'succeeded':
                ids.append((j['id'], dt))
        if ids:
            samples[k['kind']] = ids
    time.sleep(0.2)
    run = dict(re.findall(r'id=(j[0-9a-f]+) kind=\S+ status=succeeded .*?run_secs=([0-9.]+)', open(log_path).read()))
    out = []
    for kind, ids in sorted(samples.items()):
        e2e = [dt for jid, dt in ids if jid in run]
        eng = [float(run[jid]) for jid, dt in ids if jid in run]
        if e2e:
            out.append((kind, len(e2e), 1e3 * statistics.median(e2e), 1e3 * statistics.median(eng),
                        1e3 * statistics.median([a - b for a, b in zip(e2e, eng)])))
    return out


def main():
    if not os.access(BIN, os.X_OK):
        print('pool bench: %s not built' % BIN)
        return 1
    tmp = tempfile.mkdtemp(prefix='drilldyn-pool-bench-')
    data, log_path = tmp + '/data', tmp + '/server.log'
    os.makedirs(data)
    log = open(log_path, 'w')
    p = subprocess.Popen([BIN, '--listen', '127.0.0.1:0', '--data', data], stdout=subprocess.PIPE,
                         stderr=log, text=True)
    try:
        port = int(p.stdout.readline().strip().rsplit(':', 1)[-1])
        cl = Client(port)
        floor = fsync_ms(data)
        timed_wait(cl, axial_with(100.0))  # the pool's processes start here, not in the figures
        singles = [timed_wait(cl, axial_with(101.0 + 1e-3 * i))[0] for i in range(SINGLES)]
        hits = [timed_wait(cl, axial_with(101.0 + 1e-3 * i))[0] for i in range(SINGLES)]
        t_sub, t_all, inter = sweep(cl, port, CASES, 0)
        kinds = per_kind(cl, log_path)
        med, hit = 1e3 * statistics.median(singles), 1e3 * statistics.median(hits)
        print('Worker pool (issue 12), %d cores, one run:' % os.cpu_count())
        print('  fsync of the data disk (median):          %7.2f ms  (a new job needs 2 durable commits)' % floor)
        print('  single uncached modal.axial, ?wait=30:    %7.2f ms median  (%.2f x the 2-fsync floor)' % (med, med / (2 * floor)))
        print('  same requests again (cache hits):         %7.2f ms median  (computed / cached %.2f)' % (hit, med / hit))
        print('  %d-case modal.axial sweep: %.0f jobs/s end to end (%.2f s, of it %.2f s validating and'
              ' queueing the batch), %.0f jobs/s run' % (CASES, CASES / t_all, t_all, t_sub, CASES / max(t_all - t_sub, 1e-9)))
        if inter:
            print('  interactive ?wait jobs during the sweep: %d, median %.2f ms, max %.2f ms'
                  % (len(inter), 1e3 * statistics.median(inter), 1e3 * max(inter)))
        print('  per kind (median of up to %d uncached ?wait jobs):' % PER_KIND)
        print('    %-22s %4s %12s %12s %12s %8s' % ('kind', 'n', 'end-to-end', 'api_job_run', 'overhead', 'eng/e2e'))
        for kind, n, e2e, eng, ovh in kinds:
            print('    %-22s %4d %9.2f ms %9.2f ms %9.2f ms %8.2f' % (kind, n, e2e, eng, ovh, eng / e2e if e2e else 0))
    finally:
        p.terminate()
        p.wait(30)
        log.close()
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
