"""tests/http/test_stickslip_http.py: torsional.stick_slip end to end over HTTP (issue 17,
DESIGN 5.5): a job in an inclined well submitted, waited for, its result (series and summary,
the static friction torque against the closed form mu_s w sin(a) r L written here), its CSV,
a two-job batch whose CSV summary carries the kind's headlines, a steady start on both sides of
the critical rpm of the same model's stability analysis (growth into stick-slip below, decay
above), and 422s naming the path.
Python 3 standard library only."""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import Server, check, done, is_error  # noqa: E402

IN = 0.0254
OD, ID, L, INC = 5 * IN, 4.276 * IN, 1530.7, 37.3
MUS, MUD = 0.31, 0.217


def request(rpm="60 rpm", survey=None, **params):
    p = {"friction": {"static": MUS, "dynamic": MUD},
         "top_drive": {"inertia": "2900 kg*m2", "rpm": rpm,
                       "controller": {"type": "pi", "kp": "38000 N*m*s/rad", "ki": "100000 N*m/rad"},
                       "ramp": "1 s"},
         "duration": "6 s", "tolerance": 0.02}
    p.update(params)
    return {"kind": "torsional.stick_slip",
            "model": {"material": {"shear_modulus": "79.3 GPa", "density": "7850 kg/m3"},
                      "sections": [{"length": "%g m" % L, "outer_diameter": "5 in",
                                    "inner_diameter": "4.276 in"}],
                      "mud": {"density": "1240 kg/m3"},
                      "well": {"survey": survey or [{"md": "0 m", "inclination": "%g deg" % INC}]}},
            "params": p}


srv = Server(workers=1).start()


def run_job(req):
    st, j, _ = srv.submit(req, wait=60)
    if st in (200, 201) and j and j.get("status") not in ("succeeded", "failed", "cancelled"):
        j = srv.wait_job(j["id"], timeout=90)
    return st, j


st, j = run_job(request())
check("a stick-slip job is accepted (201) and succeeds", st == 201 and j and j.get("status") == "succeeded",
      (st, j))
jid = (j or {}).get("id")
st, res, _ = srv.json("GET", "/api/v1/jobs/%s/result" % jid)
series = ("time_s", "surface_rpm", "bit_rpm", "surface_torque_n_m", "bit_torque_n_m")
summary = ("regime", "stick_slip_severity", "period_s", "bit_rpm_max", "surface_torque_min_n_m",
           "surface_torque_max_n_m", "stuck_fraction", "static_friction_torque_n_m",
           "twist_at_breakover_rad", "rotating_friction_torque_n_m")
ok = st == 200 and isinstance(res, dict)
n = len(res.get("time_s", [])) if ok else 0
check("the result has the five series of one length (%d samples)" % n,
      ok and n > 100 and all(isinstance(res.get(k), list) and len(res[k]) == n for k in series), st)
check("the result has the summary fields", ok and all(k in res for k in summary),
      [k for k in summary if not ok or k not in res])
check("regime is one of smooth, torsional_oscillation, stick_slip",
      ok and res.get("regime") in ("smooth", "torsional_oscillation", "stick_slip"), ok and res.get("regime"))
# closed form: a straight inclined well, buoyed weight per metre w = g A (rho_s - rho_mud)
w = 9.80665 * math.pi / 4 * (OD ** 2 - ID ** 2) * (7850 - 1240)
ts = MUS * w * math.sin(math.radians(INC)) * OD / 2 * L
got = res.get("static_friction_torque_n_m", 0) if ok else 0
check("static friction torque = mu_s w sin(a) r L within 1 %% (%.6g vs %.6g N m)" % (got, ts),
      abs(got - ts) <= 0.01 * ts, got)
check("the series start at rest and the top drive reaches the setpoint (60 rpm within 10 %)",
      ok and abs(res["surface_rpm"][0]) < 1e-9 and abs(sum(res["surface_rpm"][-n // 4:]) / (n // 4) - 60) < 6,
      ok and res["surface_rpm"][-1])
st, hd, data = srv.request("GET", "/api/v1/jobs/%s/result?format=csv" % jid)
lines = data.decode(errors="replace").splitlines()
check("the result as CSV: the five series, a row per sample",
      st == 200 and hd.get("content-type", "").startswith("text/csv") and
      lines[:1] == [",".join(series)] and len(lines) == n + 1, (st, lines[:2], len(lines)))

# a batch over rpm: the CSV summary carries the headlines of the kind's row
st, b, _ = srv.json("POST", "/api/v1/batches", {"jobs": [request("40 rpm"), request("90 rpm")]})
check("a batch of two stick-slip jobs is accepted", st in (200, 201) and b and "id" in b, (st, b))
if b and "id" in b:
    for jb in b.get("jobs", []):
        if jb.get("id"):
            srv.wait_job(jb["id"], timeout=90)
    st, hd, data = srv.request("GET", "/api/v1/batches/%s?format=csv" % b["id"])
    head = data.decode(errors="replace").splitlines()[:1]
    check("the batch summary has the headline columns regime, stick_slip_severity, bit_rpm_max, period_s",
          st == 200 and head and all(c in head[0].split(",") for c in
                                     ("regime", "stick_slip_severity", "bit_rpm_max", "period_s")), (st, head))

# Both sides of the critical speed from a steady start (params.initial "steady"): a uniform
# vertical string, no string friction, a massless Stribeck bit and a PI drive (kp = 3 Z, a small
# ki), the critical rpm from the stability analysis of the same model (engine test:
# test_steady_start checks the growth rates themselves against Re(s_1) within 1 %).
G, RHO, LS = 79.3e9, 7850.0, 1000.0
JP = math.pi / 32 * (OD ** 4 - ID ** 4)
Z = JP * math.sqrt(G * RHO)


def stribeck_request(rpm, initial=None, duration="2 s"):
    p = {"friction": {"static": 0, "dynamic": 0},
         "top_drive": {"inertia": "0 kg*m2", "rpm": "%.9g rpm" % rpm,
                       "controller": {"type": "pi", "kp": "%.9g N*m*s/rad" % (3 * Z), "ki": "200 N*m/rad"}},
         "bit": {"mode": "on_bottom", "law": "stribeck", "wob": "28830 N", "bit_radius": "0.108 m",
                 "mu_static": 0.8, "mu_dynamic": 0.5, "decay_speed": "%.9g rpm" % (4 * 60 / (2 * math.pi))},
         "duration": duration, "output_interval": "0.01 s", "tolerance": 0.004}
    if initial:
        p["initial"] = initial
    return {"kind": "torsional.stick_slip",
            "model": {"material": {"shear_modulus": "79.3 GPa", "density": "7850 kg/m3"},
                      "sections": [{"length": "%g m" % LS, "outer_diameter": "5 in", "inner_diameter": "4.276 in"}]},
            "params": p}


st, j = run_job(stribeck_request(30))
st, res, _ = srv.json("GET", "/api/v1/jobs/%s/result" % (j or {}).get("id"))
stab = (res or {}).get("stability") or {}
crit = stab.get("critical_rpm")
modes = stab.get("modes") or []
check("the stability analysis gives a critical rpm (%s) and only oscillatory modes (%s Hz), the drive's "
      "real root listed apart as overdamped (%s)" % (crit, [m.get("frequency_hz") for m in modes],
                                                     stab.get("overdamped")),
      isinstance(crit, (int, float)) and crit > 0 and len(modes) == 3 and
      all(m.get("frequency_hz", 0) > 0.1 for m in modes) and len(stab.get("overdamped") or []) == 1, stab)
if isinstance(crit, (int, float)) and crit > 0:
    for side, rpm in (("below", 0.8 * crit), ("above", 1.25 * crit)):
        st, j = run_job(stribeck_request(rpm, "steady", "40 s"))
        st, res, _ = srv.json("GET", "/api/v1/jobs/%s/result" % (j or {}).get("id"))
        ok = st == 200 and isinstance(res, dict) and len(res.get("bit_rpm", [])) > 100
        b = res.get("bit_rpm", []) if ok else []
        g = ((res or {}).get("stability") or {}).get("modes", [{}])[0].get("growth_rate_per_s")
        dev0 = max(abs(x - rpm) for x in b[:100]) if ok else 0  # the first second
        dev1 = max(abs(x - rpm) for x in b[-100:]) if ok else 0  # the last second
        check("steady start at %.4g rpm (%s the critical %.4g): starts at rpm x (1 + the default "
              "initial_perturbation 0.01) (%.6g)" % (rpm, side, crit,
                                                                                              b[0] if b else 0),
              ok and abs(b[0] - 1.01 * rpm) <= 1e-6 * rpm)
        if side == "below":
            check("below the critical rpm the 1 %% perturbation grows into stick-slip (regime %s, growth %s/s)"
                  % (res.get("regime") if ok else None, g),
                  ok and res.get("regime") == "stick_slip" and g > 0, (dev0, dev1))
        else:
            # the first mode decays at ~0.23/s: over 39 s the swing falls by e^-9; 1e-2 leaves room
            # for the slow drive root and the other modes
            check("above the critical rpm it decays (regime %s, growth %s/s, swing %.3g -> %.3g rpm)"
                  % (res.get("regime") if ok else None, g, dev0, dev1),
                  ok and res.get("regime") == "smooth" and g < 0 and dev1 < 1e-2 * dev0, (dev0, dev1))
bad = stribeck_request(30)
bad["params"]["initial_perturbation"] = 0.01
st, r, _ = srv.submit(bad)
check("initial_perturbation without initial steady is 422 at params.initial_perturbation",
      st == 422 and is_error(r, "invalid_value", "params.initial_perturbation"), (st, r))
bad = stribeck_request(30, "steady")
bad["params"]["top_drive"]["controller"]["ki"] = "0 N*m/rad"
st, r, _ = srv.submit(bad)
check("a steady start on a drive without integral action (no steady state at the setpoint) is 422 at "
      "params.initial", st == 422 and is_error(r, "invalid_value", "params.initial"), (st, r))

# 422s with the path
st, r, _ = srv.submit(request(survey=[{"md": 0, "inclination": 0}, {"md": "800 m", "inclination": "10 deg"},
                                      {"md": "700 m", "inclination": "20 deg"}]))
check("a survey not increasing in depth is 422 at model.well.survey[2].md",
      st == 422 and is_error(r, "invalid_value", "model.well.survey[2].md"), (st, r))
st, r, _ = srv.submit(request(survey=[{"md": 0, "inclination": "200 deg"}]))
check("an inclination over 180 deg is 422 at model.well.survey[0].inclination",
      st == 422 and is_error(r, "invalid_value", "model.well.survey[0].inclination"), (st, r))
st, r, _ = srv.submit(request(friction={"static": 0.2, "dynamic": 0.3}))
check("dynamic friction above static is 422 at params.friction.dynamic",
      st == 422 and is_error(r, "invalid_value", "params.friction.dynamic"), (st, r))
st, r, _ = srv.submit(request(survey=[{"md": 0, "inclination": "-3 deg"}]))
check("a negative inclination is 422 at model.well.survey[0].inclination",
      st == 422 and is_error(r, "invalid_value", "model.well.survey[0].inclination"), (st, r))
st, r, _ = srv.submit(request(friction={"static": -0.1, "dynamic": 0}))
check("a negative friction coefficient is 422 at params.friction.static",
      st == 422 and is_error(r, path="params.friction.static"), (st, r))
bad = request()
bad["params"]["top_drive"]["controller"]["kp"] = "-5 N*m*s/rad"
st, r, _ = srv.submit(bad)
check("a PI controller unstable on the rigid string is 422 at params.top_drive.controller.kp",
      st == 422 and is_error(r, "invalid_value", "params.top_drive.controller.kp"), (st, r))
rc = srv.stop()
check("it stops with 0", rc == 0, rc)
done()
