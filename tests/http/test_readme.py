"""tests/http/test_readme.py: every ```sh block of README.md that talks to the server (it
calls curl or the README's post helper) runs literally, from the repository root, against
the real server, so the README cannot drift from the API. The only change made to a block
is the address: 127.0.0.1:8080 becomes the test server's port (a block that obtains an
upload or job id itself keeps it in its own shell variable). Blocks run in order in one
shell each, after the README's own definition block (DD=..., post()) when they come after
it. A block passes when sh exits 0, prints something, prints no error object and no job
that did not succeed. The identify examples are then checked against the parameters
examples/make_logs.py generated their logs from (the documented meaning of the sample
logs)."""
import cmath
import json
import math
import os
import re
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import Server, check, done, SLOW  # noqa: E402

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
with open(os.path.join(ROOT, "README.md")) as f:
    readme = f.read()
blocks = re.findall(r"^```sh\n(.*?)^```", readme, re.S | re.M)
talking = [b for b in blocks if re.search(r"\bcurl\b|^post\b|\| post\b", b, re.M)]
check("the README has its curl examples (every job kind, uploads)", len(talking) >= 15, len(talking))

srv = Server(workers=2).start()
# the server runs from the repository root, as make run does (it serves ./static)
base = "127.0.0.1:%d" % srv.port
prelude = ""
outputs = []
for i, block in enumerate(talking):
    script = block.replace("127.0.0.1:8080", base)
    first = block.strip().splitlines()[0][:70]
    if re.search(r"^post\(\)", block, re.M):
        prelude = script  # the definition block: kept for the blocks after it
    try:
        p = subprocess.run(["sh", "-c", prelude + "\n" + script if prelude != script else script],
                           cwd=ROOT, capture_output=True, text=True, timeout=120 * SLOW)
        out, err, rc = p.stdout, p.stderr, p.returncode
    except subprocess.TimeoutExpired:
        out, err, rc = "", "timed out", -1
    outputs.append(out)
    if prelude == script:
        check("README block %d (definitions) runs: %s" % (i + 1, first), rc == 0, err[-300:])
        continue
    bad = re.search(r'"error"\s*:\s*\{', out) or re.search(r'"status"\s*:\s*"(failed|cancelled)"', out)
    check("README block %d runs and succeeds: %s" % (i + 1, first),
          rc == 0 and out.strip() and not bad and "Warning" not in err,
          "rc=%s out=%r err=%r" % (rc, out[:400], err[-300:]))


# ---- the sample logs mean what examples/make_logs.py says ----------------------------------
def job_of(text, kind):
    for m in re.finditer(r'\{"id":"(j[0-9a-f]+)","kind":"%s"' % re.escape(kind), text):
        return m.group(1)
    return None


def result(job):
    st, r, _ = srv.json("GET", "/api/v1/jobs/%s/result" % job)
    return r if st == 200 else None


sys.path.insert(0, os.path.join(ROOT, "examples"))
import make_logs  # noqa: E402

all_out = "".join(outputs)
surf = job_of(all_out, "identify.surface")
r = result(surf) if surf else None
if check("the identify.surface example gave a result", r and "bit_force" in r, surf):
    # the engine's external bit force is positive down; the generator's is compression +
    w0 = 2 * math.pi * make_logs.RPM / 60
    err2 = ref2 = 0.0
    for t, f in zip(r["time_s"], r["bit_force"]):
        if 1.0 <= t <= r["reliable_until_s"] - 1.0:
            want = -sum((a * cmath.exp(1j * (n * w0 * t + math.radians(ph)))).real
                        for n, a, ph in make_logs.HARMONICS)
            err2 += (f - want) ** 2
            ref2 += want ** 2
    rel = math.sqrt(err2 / ref2) if ref2 else 1
    # 10 %: the log carries 6 decimals at 200 Hz and starts in the steady state the
    # identification cannot know it is in (its start-up and record-end effects reach ~1 s
    # in); measured 3 %
    check("identify.surface recovers the generator's bit force within 10 %% RMS (%.1f %%)" % (100 * rel),
          rel < 0.10, rel)

acc = None
for m in re.finditer(r'\{"id":"(j[0-9a-f]+)","kind":"identify.whirl"', all_out):
    rr = result(m.group(1))
    if rr and "whirl_speed_hz" in rr:
        acc = acc or []
        acc.append(rr)
if check("both identify.whirl examples gave results", acc and len(acc) == 2, acc and len(acc)):
    for rr in acc:
        # accelerometer offsets (eq. 7.17) bias the rotation speed by about 1 % (their
        # difference over 2 R1, against R1 w^2); the whirl radius and speed within 3 %
        check("identify.whirl finds the generator's backward whirl (%.3f Hz, %.2f mm)"
              % (rr["whirl_speed_hz"], rr["whirl_radius_m"] * 1e3),
              rr["regime"] == "backward"
              and abs(rr["whirl_speed_hz"] / make_logs.WHIRL_HZ - 1) < 0.03
              and abs(rr["whirl_radius_m"] / make_logs.WHIRL_R - 1) < 0.03, rr.get("regime"))

# the committed logs are what the documented script writes, byte for byte
import filecmp  # noqa: E402
import tempfile  # noqa: E402
with tempfile.TemporaryDirectory(prefix="drilldyn-logs-") as d:
    gen = subprocess.run([sys.executable, os.path.join(ROOT, "examples", "make_logs.py"), d],
                         capture_output=True, text=True, timeout=120 * SLOW)
    logs = sorted(os.listdir(os.path.join(ROOT, "examples", "logs")))
    same = [f for f in logs if os.path.isfile(os.path.join(d, f))
            and filecmp.cmp(os.path.join(d, f), os.path.join(ROOT, "examples", "logs", f), shallow=False)]
    check("examples/make_logs.py writes the committed sample logs again", gen.returncode == 0 and same == logs
          and len(logs) >= 4, (gen.stderr[-300:], sorted(set(logs) - set(same))))
with open(os.path.join(ROOT, "examples", "logs", "surface.las"), "rb") as f:
    st, up, _ = srv.json("POST", "/api/v1/uploads", f.read(), {"Content-Type": "text/plain"})
check("the LAS 2.0 sample log uploads with its three curves", st in (200, 201)
      and "HKLD" in json.dumps(up) and "ACC" in json.dumps(up), (st, up))

st, h, _ = srv.json("GET", "/api/v1/health")
check("the server the README ran against serves a complete dashboard", h.get("static") == "ok", h)
srv.stop()
done()
