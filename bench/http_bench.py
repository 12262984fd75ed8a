#!/usr/bin/env python3
"""make bench: jobs per second through HTTP against a live server on an ephemeral port,
for distinct requests (each one computed) and for the same requests again (cache hits).
The cached rate is the baseline the computed rate is compared with, both from this run."""
import json, os, shutil, subprocess, sys, tempfile, threading, time, urllib.request

BIN = os.environ.get('DRILLDYN_BIN', 'build/drilldyn')
N = int(os.environ.get('BENCH_JOBS', '200'))
CLIENTS = 4


def request(i):
    secs = [("5 m", "12 in"), ("5 m", "8 in"), ("200 m", "5 in"), ("200 m", "6 in"),
            ("50 m", "8 in"), ("40 m", "9 in"), ("%.3f m" % (30 + 0.01 * i), "11 in")]
    return {"kind": "modal.axial",
            "model": {"sections": [{"length": l, "outer_diameter": d, "inner_diameter": "2.8 in"} for l, d in secs],
                      "top": {"axial": {"mass": "23765 kg", "stiffness": "1e7 N/m"}}},
            "params": {"modes": 7, "max_frequency": "30 Hz"}}


def post(base, body):
    req = urllib.request.Request(base + '/api/v1/jobs?wait=60', data=json.dumps(body).encode(),
                                 headers={'Content-Type': 'application/json'}, method='POST')
    with urllib.request.urlopen(req, timeout=120) as r:
        return json.loads(r.read())


def run(base, ids):
    errors = []
    def worker(chunk):
        for i in chunk:
            try:
                j = post(base, request(i))
                if j.get('status') != 'succeeded':
                    errors.append(j.get('status'))
            except Exception as e:  # noqa: BLE001 - counted and reported
                errors.append(str(e))
    chunks = [ids[k::CLIENTS] for k in range(CLIENTS)]
    t0 = time.time()
    th = [threading.Thread(target=worker, args=(c,)) for c in chunks]
    for t in th:
        t.start()
    for t in th:
        t.join()
    return time.time() - t0, errors


def main():
    if not os.access(BIN, os.X_OK):
        print('http bench: %s not built' % BIN)
        return 1
    data = tempfile.mkdtemp(prefix='drilldyn-bench-')
    p = subprocess.Popen([BIN, '--listen', '127.0.0.1:0', '--data', data], stdout=subprocess.PIPE,
                         stderr=subprocess.DEVNULL, text=True)
    try:
        line = p.stdout.readline()
        base = line.strip().split('listening on ')[-1]
        ids = list(range(N))
        t_new, e1 = run(base, ids)
        t_hit, e2 = run(base, ids)
        print('HTTP jobs (%d modal.axial requests, %d clients):' % (N, CLIENTS))
        print('  distinct (computed): %8.1f jobs/s%s' % (N / t_new, '  errors: %d' % len(e1) if e1 else ''))
        print('  cached (baseline):   %8.1f jobs/s%s' % (N / t_hit, '  errors: %d' % len(e2) if e2 else ''))
        print('  ratio computed / cached: %.2f' % (t_hit / t_new))
    finally:
        p.terminate()
        p.wait(10)
        shutil.rmtree(data, ignore_errors=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
