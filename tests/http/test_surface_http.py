"""tests/http/test_surface_http.py: the bit seen from the surface (thesis sec. 3.2.6, eq.
3.9-3.11) through the live server: surface logs made here by an independent time integration
for a known bit force are uploaded (POST /api/v1/uploads), identify.surface runs as a job, and
the identified bit force and displacement are checked against the truth within 3 % RMS; bad
uploads, bad channels and bad grids answer with the right 4xx naming line, column or field.

The reference (independent of the engine): the Table 3.1 string on the Fig. 3.1 hook, as a
lumped-mass chain of 5 m bar elements (every section length is a multiple of 5 m) with the
distributed viscous damping of sec. 3.2.6 (100 N s/m2, lumped at the nodes), integrated by the
central-difference method from rest (velocities at half steps, damping on the mean of the two
half-step velocities, so that m a_n + c v_n = f(u_n) + F_n holds at every step exactly).
Accuracy at the frequencies present (the triangle's 9th harmonic is 15 Hz, k h = 0.09): the
dispersion error of the lumped chain with central differences, (k h)^2 (1 - r^2) / 24 with the
Courant number r = 0.52, is 3e-4; the sensor force from the equilibrium of the half element
below the sensor node is second order, (k h)^2 / 8 = 1e-3. The 3 % bar of the issue is far
above both."""
import math
import os
import sys

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import Server, check, done, is_error  # noqa: E402

IN = 0.0254
E, G, RHO, C_DAMP = 210e9, 81e9, 7800.0, 100.0
# Table 3.1: outer radii (in), lengths (m); inner radius 1.4 in
RO = [6.0, 4.0, 2.5, 3.0, 4.0, 4.5, 5.5]
LEN = [5, 5, 200, 200, 50, 40, 30]
HOOK_M, HOOK_K, HOOK_C = 23765.0, 1e7, 40000.0
TOP_J, TOP_KT, TOP_CT = 2000.0, 400.0, 8000.0  # Fig. 3.1 rotary table
SENSOR_AT = 10.0
H = 5.0          # element length (m)
DT = 0.0005      # integration step (s): c dt / h = 0.52
EVERY = 2        # records at 1 ms
T_END = 8.0      # s


def generate(load, torsional=False):
    """(t[], sensor tension[], sensor displacement[], bit force[], bit displacement[]) of the
    chain under the external bit force load(t) (positive down), from rest. torsional: the same
    equations with G J, rho J, the damping c J / A (the engine's torsional counterpart of the
    distributed damping) and the hook's torsional inertia, stiffness and damping; the force
    record is then the transmitted torque, minus the chain's "tension" G J theta'."""
    ea, ra, ca = [], [], []  # per element: EA (N), rho A (kg/m), damping (N s/m2)
    for r, l in zip(RO, LEN):
        a = math.pi * ((r * IN) ** 2 - (1.4 * IN) ** 2)
        j = math.pi / 2 * ((r * IN) ** 4 - (1.4 * IN) ** 4)
        for _ in range(int(round(l / H))):
            ea.append(G * j if torsional else E * a)
            ra.append(RHO * j if torsional else RHO * a)
            ca.append(C_DAMP * j / a if torsional else C_DAMP)
    top_m, top_k, top_c = (TOP_J, TOP_KT, TOP_CT) if torsional else (HOOK_M, HOOK_K, HOOK_C)
    sign = -1.0 if torsional else 1.0
    ne = len(ea)
    nn = ne + 1
    k = [e / H for e in ea]
    m = [0.0] * nn
    c = [0.0] * nn
    for e in range(ne):
        m[e] += ra[e] * H / 2
        m[e + 1] += ra[e] * H / 2
        c[e] += ca[e] * H / 2
        c[e + 1] += ca[e] * H / 2
    m[0] += top_m
    c[0] += top_c
    s = int(round(SENSOR_AT / H))
    dplus = [mi + DT * ci / 2 for mi, ci in zip(m, c)]
    dminus = [mi - DT * ci / 2 for mi, ci in zip(m, c)]
    u = [0.0] * nn
    v = [0.0] * nn          # v at n - 1/2
    nsteps = int(round(T_END / DT))
    out = ([], [], [], [], [])
    rng = range(1, nn - 1)
    for n in range(nsteps + 1):
        t = n * DT
        fb = load(t)
        # internal forces: tension of element e is k_e (u_{e+1} - u_e)
        ten = [k[e] * (u[e + 1] - u[e]) for e in range(ne)]
        f = [0.0] * nn
        f[0] = ten[0] - top_k * u[0]
        for i in rng:
            f[i] = ten[i] - ten[i - 1]
        f[nn - 1] = -ten[ne - 1] + fb
        vnew = [(dminus[i] * v[i] + DT * f[i]) / dplus[i] for i in range(nn)]
        if n % EVERY == 0:
            # tension just below the sensor node: the element's tension at its midpoint less the
            # inertia and damping of the half element between the node and the midpoint
            a_s = (vnew[s] - v[s]) / DT
            v_s = (vnew[s] + v[s]) / 2
            out[0].append(t)
            out[1].append(sign * (ten[s] - ra[s] * H / 2 * a_s - ca[s] * H / 2 * v_s))
            out[2].append(u[s])
            out[3].append(fb)
            out[4].append(u[nn - 1])
        v = vnew
        u = [u[i] + DT * v[i] for i in range(nn)]
    return out


def sine(t):
    return 2e4 * math.sin(2 * math.pi * 2.385 * t)  # Fig. 3.5: 20 kN


def torque(t):
    return 1e3 * math.sin(2 * math.pi * 1.3 * t)  # 1 kN m between the 2nd and 3rd modes


def triangle(t):
    # Fig. 3.6: a 20 kN triangle wave at 1.7 Hz, 0 at t = 0, rising first
    return 2e4 * (2 / math.pi) * math.asin(max(-1.0, min(1.0, math.sin(2 * math.pi * 1.7 * t))))


def csv_of(rec):
    rows = ["# Table 3.1 string, lumped-mass central-difference reference", "time,hookload,disp"]
    rows += ["%.6f,%.10g,%.10g" % (t, f, x) for t, f, x in zip(rec[0], rec[1], rec[2])]
    return "\n".join(rows) + "\n"


MODEL = {
    "material": {"youngs_modulus": "210 GPa", "shear_modulus": "81 GPa", "density": "7800 kg/m3",
                 "poisson_ratio": 0.3},
    "sections": [{"name": "s%d" % (i + 1), "length": "%d m" % LEN[i], "outer_diameter": "%g in" % (2 * RO[i]),
                  "inner_diameter": "2.8 in"} for i in range(7)],
    "components": [{"type": "sensor", "name": "surface", "at": "10 m"}],
    "top": {"axial": {"mass": "23765 kg", "stiffness": "1e7 N/m", "damping": "40000 N*s/m"},
            "torsional": {"inertia": "2000 kg*m2", "stiffness": "400 N*m/rad", "damping": "8000 N*m*s/rad"}},
    "bit": {"axial": "free"},
    "damping": {"model": "viscous", "coefficient": "100 N*s/m2"},
}
CHANNELS = {"time": "time", "force": "hookload", "displacement": "disp"}


def surface_job(upload, channels=None, sensor="surface", field="axial"):
    return {"kind": "identify.surface", "model": MODEL,
            "params": {"upload": upload, "sensor": sensor, "field": field, "channels": channels or CHANNELS}}


def rms_rel(got, want):
    d = sum((g - w) ** 2 for g, w in zip(got, want))
    r = sum(w * w for w in want)
    return math.sqrt(d / r) if r > 0 else float("inf")


CAP = 1 << 20
srv = Server(workers=1, config="upload_max = 1M\n").start()


def upload(body, ctype="text/csv"):
    return srv.json("POST", "/api/v1/uploads", body, {"Content-Type": ctype})


def run_job(req):
    """(status of the POST, the finished job or the POST's body)."""
    st, j, _ = srv.submit(req, wait=60)
    if st in (200, 201) and j and j.get("status") not in ("succeeded", "failed", "cancelled"):
        j = srv.wait_job(j["id"], timeout=90)
    return st, j


sine_id = None
# ---- identification of the Fig. 3.5 sine and Fig. 3.6 triangle bit forces ------------------
for name, load, field in (("sine", sine, "axial"), ("triangle", triangle, "axial"),
                          ("torsional sine", torque, "torsional")):
    rec = generate(load, field == "torsional")
    body = csv_of(rec)
    st, up, _ = upload(body)
    check("%s: the surface log uploads (201, 3 columns, %d rows)" % (name, len(rec[0])),
          st == 201 and up and up.get("rows") == len(rec[0]) and
          [c["name"] for c in up.get("columns", [])] == ["time", "hookload", "disp"], (st, up))
    if st != 201:
        continue
    st, j = run_job(surface_job(up["id"], field=field))
    check("%s: identify.surface is accepted (201) and succeeds" % name,
          st == 201 and j and j.get("status") == "succeeded", (st, j))
    if not j or j.get("status") != "succeeded":
        continue
    st, res, _ = srv.json("GET", "/api/v1/jobs/%s/result" % j["id"])
    ok = st == 200 and isinstance(res, dict) and all(
        isinstance(res.get(k), list) and len(res[k]) == len(rec[0])
        for k in ("time_s", "bit_force", "bit_displacement"))
    check("%s: the result has time_s, bit_force, bit_displacement of %d samples" % (name, len(rec[0])),
          ok, (st, {k: len(v) if isinstance(v, list) else v for k, v in (res or {}).items()}))
    if not ok:
        continue
    # compare up to 0.5 s before the record's end: the bit at t needs the sensor data one wave
    # travel time (0.1 s) after t, and there are none after the end
    nc = len(rec[0]) - 500
    ef = rms_rel(res["bit_force"][:nc], rec[3][:nc])
    ex = rms_rel(res["bit_displacement"][:nc], rec[4][:nc])
    check("%s: the bit force is recovered within 3 %% RMS (%.2e)" % (name, ef), ef < 0.03, ef)
    check("%s: the bit displacement is recovered within 3 %% RMS (%.2e)" % (name, ex), ex < 0.03, ex)
    check("%s: time_s follows the log's time column" % name,
          abs(res["time_s"][1] - 0.001) < 1e-9 and abs(res["time_s"][-1] - T_END) < 1e-6, res["time_s"][-1])
    st, hd, data = srv.request("GET", "/api/v1/jobs/%s/result?format=csv" % j["id"])
    lines = data.decode(errors="replace").splitlines()
    check("%s: the result as CSV: a header and one row per sample" % name,
          st == 200 and hd.get("content-type", "").startswith("text/csv") and
          lines[:1] == ["time_s,bit_force,bit_displacement"] and len(lines) == len(rec[0]) + 1,
          (st, hd.get("content-type"), lines[:2], len(lines)))
    if name == "sine":
        sine_id = up["id"]
        st, j2 = run_job(surface_job(up["id"], field=field))
        check("the same identification again is the cached job (200, cached)",
              st == 200 and j2 and j2.get("id") == j["id"] and j2.get("cached") is True, (st, j2))

# ---- bad uploads: 413 before the body is read, 422 naming line and column -------------------
line, head = srv.raw_head_only("POST", "/api/v1/uploads", {"Content-Type": "text/csv",
                                                         "Content-Length": str(CAP + 1)})
check("an upload declared past the cap is 413 before it is read", " 413 " in line, line)
check("the 413 carries the too_large error body", b'"too_large"' in head, head[-200:])
line = srv.chunked_post("/api/v1/uploads", "text/csv", 2 * CAP, chunk=65536, fill=b"1")
check("a chunked upload past the cap is 413", " 413 " in line, line)
st, bad, _ = upload("time,hookload,disp\n0,1,2\n0.001,1\n0.002,1,2\n")
msg = (bad or {}).get("error", {}).get("message", "")
check("a ragged row is 422 invalid_log naming line 3", st == 422 and is_error(bad, "invalid_log") and
      "line 3" in msg, (st, bad))
st, bad, _ = upload("time,hookload,disp\n0,1,2\n0.001,1,2\n0.002,1,x7\n")
msg = (bad or {}).get("error", {}).get("message", "")
check("a non-numeric cell is 422 invalid_log naming line 4 and column 3",
      st == 422 and is_error(bad, "invalid_log") and "line 4" in msg and "column 3" in msg, (st, bad))

# ---- bad channels, sensors and time columns -------------------------------------------------
if sine_id:
    st, j = run_job(surface_job(sine_id, {"time": "time", "force": "wob", "displacement": "disp"}))
    err = (j or {}).get("error") or {}
    check("a force channel not in the log fails the job with invalid_value naming "
          "params.channels.force", st == 201 and j.get("status") == "failed" and
          err.get("code") == "invalid_value" and "params.channels.force" in err.get("message", ""), (st, j))
    st, r, _ = srv.json("GET", "/api/v1/jobs/%s/result" % (j or {}).get("id"))
    check("its result is 409 with the reason", st == 409 and is_error(r, "conflict") and
          "wob" in r["error"]["message"], (st, r))
st, r, _ = srv.submit(surface_job("0" * 64, sensor="downhole"))
check("a sensor the model does not have is 422 at params.sensor",
      st == 422 and is_error(r, "invalid_value", "params.sensor"), (st, r))
st, r, _ = srv.submit(surface_job("0" * 64, {"time": "time", "force": "hookload"}))
check("no motion channel is 422 at params.channels", st == 422 and is_error(r, "missing_field", "params.channels"),
      (st, r))
st, r, _ = srv.submit(surface_job("../../etc/passwd"))
check("an upload id that is a path is 422 at params.upload", st == 422 and is_error(r, "invalid_value", "params.upload"),
      (st, r))
st, r, _ = srv.submit(surface_job("f" * 64))
check("an upload that does not exist is 422 at params.upload before a job is queued",
      st == 422 and is_error(r, "invalid_value", "params.upload"), (st, r))
uneven = "time,hookload,disp\n" + "".join(
    "%.6f,%d,%d\n" % (i * 0.01 + (0.0005 if i == 20 else 0), i, i) for i in range(40))
backwards = "time,hookload,disp\n" + "".join("%.6f,%d,%d\n" % (0.39 - i * 0.01, i, i) for i in range(40))
for what, text in (("unevenly sampled (one step 5 % off)", uneven), ("decreasing", backwards)):
    st, up, _ = upload(text)
    st2, j = run_job(surface_job((up or {}).get("id", "x")))
    err = (j or {}).get("error") or {}
    check("a time column %s fails the job with invalid_log" % what,
          st == 201 and j and j.get("status") == "failed" and err.get("code") == "invalid_log", (st, st2, j))

# ---- a frequency grid past the limits -------------------------------------------------------
freq = {"kind": "response.frequency", "model": MODEL,
        "params": {"input": {"at": "bit"}, "output": {"at": "bit"},
                   "frequency": {"min": "0.1 Hz", "max": "5 kHz", "points": 100}}}
st, r, _ = srv.submit(freq)
check("a frequency grid past 1 kHz is 422 at params.frequency.max",
      st == 422 and is_error(r, "limit_exceeded", "params.frequency.max"), (st, r))
freq["params"]["frequency"] = {"min": "0.1 Hz", "max": "30 Hz", "points": 10 ** 6}
st, r, _ = srv.submit(freq)
check("a million frequency points is 422 at params.frequency.points",
      st == 422 and is_error(r, "limit_exceeded", "params.frequency.points"), (st, r))

st, h, _ = srv.json("GET", "/api/v1/health")
check("the server still answers", st == 200 and h and h.get("status") == "ok", st)
rc = srv.stop()
check("it stops with 0", rc == 0, rc)
done()
