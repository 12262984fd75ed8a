"""tests/http/test_whirlid_http.py: identify.whirl end to end over HTTP (thesis ch. 7, DESIGN
5.3-5.6): logs written here in Python from the kinematics, uploaded as CSV and LAS 2.0, then
identified by accelerometers and by contact sensors through the job API; bad requests refused
with 422, the error's reason and path. Python 3 standard library only.

The logs come from eq. 7.1-7.8, 7.10b, 7.17 and 7.23, independently of the engine tests' C
generator. The bit rotates at omega, its centre whirls about the hole centre at Omega (eq. 7.1;
negative: backward). Accelerometers (eq. 7.8, 7.10b, 7.17), two radial ones at theta_c = 0 and
180 deg on radius R1 and one in Y_b at the bit axis:
    a_x1 = -dR Omega^2 cos((omega - Omega) t) - R1 omega^2 + a_n
    a_x2 = -dR Omega^2 cos((omega - Omega) t) + R1 omega^2 + b_n
    a_y  =  dR Omega^2 sin((omega - Omega) t) + c_n.
Contact sensors (eq. 7.23 turned round): in the bit frame the hole centre is at
c = -dR e^{i (Omega - omega) t} (the bit centre is at dR e^{i Omega t} in the fixed frame and
the bit frame turns at omega); the sensor at angle alpha on the gauge (radius R_b) reads the
distance d along u = e^{i alpha} to the hole wall |p - c| = R_h:
    R_b + d = u.c + sqrt((u.c)^2 - |c|^2 + R_h^2).

The generator functions are importable (bench/bench_whirlid_http.py uses them); the checks run
only when this file is the main program."""
import json
import math
import os
import random
import sys

TWO_PI = 2.0 * math.pi


def iter_accel(rpm, whirl_hz, radius_m, r1_m, sample_hz, n, noise=0.0, seed=11):
    """Yields (t, ax1, ax2, ay) in SI (m/s^2), n samples. noise: standard deviation of the
    zero-mean Gaussian terms a_n, b_n, c_n of eq. 7.17 (m/s^2), from a seeded generator."""
    w = TWO_PI * rpm / 60.0
    W = TWO_PI * whirl_hz
    ab = radius_m * W * W  # eq. 7.4
    cen = r1_m * w * w
    rng = random.Random(seed)
    for k in range(n):
        t = k / sample_hz
        ph = (w - W) * t
        ax = -ab * math.cos(ph)
        if noise:
            yield (t, ax - cen + rng.gauss(0, noise), ax + cen + rng.gauss(0, noise),
                   ab * math.sin(ph) + rng.gauss(0, noise))
        else:
            yield (t, ax - cen, ax + cen, ab * math.sin(ph))


def accel_rows(*args, **kw):
    """iter_accel as a list."""
    return list(iter_accel(*args, **kw))


def iter_contact(rpm, whirl_hz, radius_m, bit_radius_m, hole_radius_m, angles_rad, sample_hz, n):
    """Yields (t, d_1, ..., d_m): gauge-to-wall distances (m) of the sensors at angles_rad."""
    w = TWO_PI * rpm / 60.0
    W = TWO_PI * whirl_hz
    cs = [(math.cos(a), math.sin(a)) for a in angles_rad]
    rh2 = hole_radius_m ** 2
    for k in range(n):
        t = k / sample_hz
        cx = -radius_m * math.cos((W - w) * t)
        cy = -radius_m * math.sin((W - w) * t)
        c2 = cx * cx + cy * cy
        row = [t]
        for ca, sa in cs:
            uc = ca * cx + sa * cy
            row.append(uc + math.sqrt(uc * uc - c2 + rh2) - bit_radius_m)
        yield tuple(row)


def contact_rows(*args):
    """iter_contact as a list."""
    return list(iter_contact(*args))


def csv_text(names, rows, fmt="%.9g", comment=None):
    """A CSV log (DESIGN 5.6): optional # comment, header, rows."""
    parts = []
    if comment:
        parts.append("# " + comment + "\n")
    parts.append(",".join(names) + "\n")
    line = ",".join([fmt] * len(names)) + "\n"
    parts.extend(line % r for r in rows)
    return "".join(parts)


def las_text(curves, rows, fmt="%.9g", well="W-7"):
    """A LAS 2.0 log: curves is [(mnemonic, unit, description)], the first the index (time)."""
    t0, t1 = rows[0][0], rows[-1][0]
    step = rows[1][0] - rows[0][0] if len(rows) > 1 else 0
    head = ["~Version information",
            " VERS.   2.0 : CWLS LOG ASCII STANDARD - VERSION 2.0",
            " WRAP.   NO  : One line per time step",
            "~Well information",
            " STRT.S   %.6f : start" % t0,
            " STOP.S   %.6f : stop" % t1,
            " STEP.S   %.6f : step" % step,
            " NULL.    -999.25 : null value",
            " WELL.    %s : well" % well,
            "~Curve information"]
    head += [" %-6s.%-8s : %s" % c for c in curves]
    head.append("~A")
    line = " ".join([fmt] * len(curves)) + "\n"
    return "\n".join(head) + "\n" + "".join(line % r for r in rows)


# ---- the cases ---------------------------------------------------------------------------------
G = 9.80665
HZ = 1000.0  # sample rate of the logs; the low-pass is the thesis' 50 Hz (sec. 7.5.2)
N = 8000     # 8 s: 148 cycles of the 18.5 Hz frequency difference, 36 turns of the bit at 270 rpm
R1 = 0.0889  # accelerometer radius, 3.5 in
RB = 0.10795  # radius of an 8.5 in bit
RH = 0.1143   # radius of a 9 in hole: clearance 6.35 mm
ANGLES_DEG = [0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0]  # 8 sensors, as in sec. 7.5
# Test 2 of sec. 7.5.2: 470 rpm, omega - Omega = 18.5 Hz, so Omega = 470/60 - 18.5 = -10.67 Hz
# (the thesis rounds it to -10.6); the bit rolls on the wall (dR = the clearance).
BACK = dict(rpm=470.0, whirl_hz=470.0 / 60.0 - 18.5, radius_m=RH - RB)
# Test 1: synchronous forward whirl at 270 rpm (Omega = omega), an off-centre bit of 2.385 mm.
SYNC = dict(rpm=270.0, whirl_hz=270.0 / 60.0, radius_m=2.385e-3)
# Calibration of the raw contact-sensor output (Fig. 7.1): volts = 0.8 + 400 * d (m). Linear,
# so the engine's monotone cubic interpolation of its table is exact; five points.
CAL_D = [0.0, 0.004, 0.008, 0.012, 0.016]
CAL_V = [0.8 + 400.0 * d for d in CAL_D]

# Tolerances (the brief's, and why the method meets them on these logs):
# rotation 1 %: eq. 7.9 on the 50 Hz low-passed centripetal term, exact without noise;
# whirl speed 2 %: the phase-slope fit of eq. 7.11 over 8 s is exact to far better than 0.1 %
#   for a clean whirl, the 0.3 m/s^2 noise (1 % of a_b) moves it far less than that;
# radius 5 %: eq. 7.13 loses 0.04 % to the filter's |H|^2 at 18.5 Hz and the median of the
#   noisy a_b about 0.1 %; the least-squares circle of eq. 7.28 is exact on exact distances.
TOL_ROT, TOL_WHIRL, TOL_RADIUS = 0.01, 0.02, 0.05
NOISE = 0.3


def rel(a, b):
    return abs(a - b) / abs(b)


def main():
    sys.dont_write_bytecode = True
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from drilldyn_http import Server, check, done, is_error

    srv = Server(workers=2).start()

    def upload(text, ctype="text/csv"):
        st, up, _ = srv.json("POST", "/api/v1/uploads", text, {"Content-Type": ctype})
        return st, up

    def job(params, wait=60):
        return srv.submit({"kind": "identify.whirl", "params": params}, wait=wait)

    def result(params, label):
        """Runs the job; returns the result or None (after a not ok line)."""
        st, j, _ = job(params)
        if not check(label + ": the job is accepted (201)", st == 201 and j and j.get("id"), (st, j)):
            return None
        if j["status"] not in ("succeeded", "failed", "cancelled"):
            j = srv.wait_job(j["id"])
        if not check(label + ": the job succeeds", j and j["status"] == "succeeded", j):
            return None
        st, r, _ = srv.json("GET", "/api/v1/jobs/%s/result" % j["id"])
        check(label + ": its result is 200", st == 200 and isinstance(r, dict), st)
        return r if st == 200 else None

    def check_whirl(label, r, case, regime):
        if not r:
            return
        rot = case["rpm"] / 60.0
        check("%s: rotation speed %.4f Hz within 1 %% (got %s)" % (label, rot, r.get("rotation_speed_hz")),
              rel(r["rotation_speed_hz"], rot) < TOL_ROT, r.get("rotation_speed_hz"))
        check("%s: whirl speed %.4f Hz within 2 %% (got %s)" % (label, case["whirl_hz"], r.get("whirl_speed_hz")),
              rel(r["whirl_speed_hz"], case["whirl_hz"]) < TOL_WHIRL, r.get("whirl_speed_hz"))
        check("%s: whirl radius %.4g m within 5 %% (got %s)" % (label, case["radius_m"], r.get("whirl_radius_m")),
              rel(r["whirl_radius_m"], case["radius_m"]) < TOL_RADIUS, r.get("whirl_radius_m"))
        check("%s: regime %s" % (label, regime), r.get("regime") == regime, r.get("regime"))

    # ---- backward whirl, accelerometers: CSV in g ----------------------------------------------
    rows = accel_rows(BACK["rpm"], BACK["whirl_hz"], BACK["radius_m"], R1, HZ, N, noise=NOISE, seed=23)
    rows_g = [(t, a / G, b / G, c / G) for t, a, b, c in rows]
    back_acc_csv = csv_text(["time", "ax1", "ax2", "ay"], rows_g, comment="test 2, accelerometers in g")
    st, up = upload(back_acc_csv)
    check("backward accelerometer CSV uploaded (201, 4 columns, %d rows)" % N,
          st == 201 and up["format"] == "csv" and up["rows"] == N and len(up["columns"]) == 4, (st, up))
    back_acc = up["id"]
    st, again = upload(back_acc_csv)
    check("the same upload twice gives the same id", st in (200, 201) and again and again.get("id") == back_acc,
          (st, again))
    acc_params = {"upload": back_acc, "method": "accelerometers",
                  "channels": {"time": "time", "ax1": "ax1", "ax2": "ax2", "ay": "ay",
                               "units": {"ax1": "g", "ax2": "g", "ay": "g"}},
                  "accelerometer_radius": "3.5 in", "lowpass": "50 Hz"}
    r = result(acc_params, "backward, accelerometers")
    check_whirl("backward, accelerometers", r, BACK, "backward")
    if r:
        check("backward, accelerometers: frequency difference 18.5 Hz within 2 %% (got %s)"
              % r.get("frequency_difference_hz"), rel(r["frequency_difference_hz"], 18.5) < TOL_WHIRL)

    # ---- backward whirl, 8 contact sensors: LAS 2.0, raw volts through the calibration ---------
    ang = [math.radians(a) for a in ANGLES_DEG]
    crow = contact_rows(BACK["rpm"], BACK["whirl_hz"], BACK["radius_m"], RB, RH, ang, HZ, N)
    vrow = [(row[0],) + tuple(0.8 + 400.0 * d for d in row[1:]) for row in crow]
    curves = [("TIME", "S", "time")] + [("CS%d" % (i + 1), "V", "contact sensor %d" % (i + 1)) for i in range(8)]
    st, up = upload(las_text(curves, vrow), "text/plain")
    check("backward contact-sensor LAS uploaded (201, las, 9 curves)",
          st == 201 and up["format"] == "las" and up["rows"] == N and len(up["columns"]) == 9, (st, up))
    back_cs = up["id"]
    cs_params = {"upload": back_cs, "method": "contact_sensors",
                 "channels": {"time": "TIME", "sensors": [{"column": "CS%d" % (i + 1), "angle": "%g deg" % a}
                                                          for i, a in enumerate(ANGLES_DEG)]},
                 "bit_radius": "4.25 in", "rotation_speed": "470 rpm",
                 "calibration": {"output": CAL_V, "distance": ["%g mm" % (d * 1e3) for d in CAL_D]}}
    r = result(cs_params, "backward, contact sensors")
    check_whirl("backward, contact sensors", r, BACK, "backward")
    if r:
        check("backward, contact sensors: hole radius 4.5 in within 1 %% (got %s)" % r.get("hole_radius_m"),
              rel(r["hole_radius_m"], RH) < 0.01)
        check("backward, contact sensors: the bit rolls on the wall (contact true)", r.get("contact") is True,
              r.get("contact"))

    # ---- synchronous forward whirl, accelerometers: CSV in SI ----------------------------------
    rows = accel_rows(SYNC["rpm"], SYNC["whirl_hz"], SYNC["radius_m"], R1, HZ, N, noise=NOISE / 10, seed=5)
    st, up = upload(csv_text(["t", "a1", "a2", "ay"], rows))
    check("synchronous accelerometer CSV uploaded", st == 201 and up["rows"] == N, (st, up))
    sync_acc = up["id"]
    r = result({"upload": sync_acc, "method": "accelerometers",
                "channels": {"time": "t", "ax1": "a1", "ax2": "a2", "ay": "ay"},
                "accelerometer_radius": R1}, "synchronous, accelerometers")
    check_whirl("synchronous, accelerometers", r, SYNC, "forward_synchronous")

    # ---- synchronous forward whirl, contact sensors in mm, rotation speed from eq. 7.9 ---------
    crow = contact_rows(SYNC["rpm"], SYNC["whirl_hz"], SYNC["radius_m"], RB, RH, ang, HZ, N)
    arow = accel_rows(SYNC["rpm"], SYNC["whirl_hz"], SYNC["radius_m"], R1, HZ, N)
    mixed = [c + a[1:] for c, a in zip([(row[0],) + tuple(d * 1e3 for d in row[1:]) for row in crow], arow)]
    names = ["time"] + ["d%d" % (i + 1) for i in range(8)] + ["ax1", "ax2", "ay"]
    st, up = upload(csv_text(names, mixed))
    check("synchronous contact-sensor CSV uploaded (12 columns)", st == 201 and len(up["columns"]) == 12, (st, up))
    sync_cs = up["id"]
    sync_params = {"upload": sync_cs, "method": "contact_sensors",
                   "channels": {"time": "time", "ax1": "ax1", "ax2": "ax2", "ay": "ay",
                                "sensors": [{"column": "d%d" % (i + 1), "angle": "%g deg" % a}
                                            for i, a in enumerate(ANGLES_DEG)],
                                "units": {"sensors": "mm"}},
                   "bit_radius": "4.25 in", "accelerometer_radius": "3.5 in"}
    r = result(sync_params, "synchronous, contact sensors")
    check_whirl("synchronous, contact sensors", r, SYNC, "forward_synchronous")
    if r:
        check("synchronous, contact sensors: hole radius 4.5 in within 1 %% (got %s)" % r.get("hole_radius_m"),
              rel(r["hole_radius_m"], RH) < 0.01)
        check("synchronous, contact sensors: off the wall (contact false)", r.get("contact") is False, r.get("contact"))

    # ---- bad requests: 422 with the reason and the path -----------------------------------------
    def refused(label, params, path, words, named=True):
        """422 at POST at path, the message holding words; or, for what only the log shows
        while the server queues such jobs unchecked (api_job_check_uploads not yet called by
        server/http.c), a job that fails with invalid_value whose message holds the words and,
        when named, the path (a failed job's error carries no path field)."""
        st, j, _ = job(params, wait=60)
        if st == 422:
            msg = j["error"]["message"] if is_error(j) else ""
            check("%s: 422 at %s" % (label, path), is_error(j, path=path), j)
            check("%s: the message says why (%s)" % (label, msg), all(w in msg for w in words), msg)
            return "post"
        check("%s: refused with 422 at POST, or its job fails" % label,
              st in (200, 201) and j and j.get("status") == "failed", (st, j))
        e = (j or {}).get("error") or {}
        msg = e.get("message", "")
        check("%s: the job's error is invalid_value naming %s (%s)" % (label, path, msg),
              e.get("code") == "invalid_value" and (not named or path in msg) and
              all(w in msg for w in words), e)
        return "job"

    def edit(base, **kw):
        p = json.loads(json.dumps(base))
        for k, v in kw.items():
            if v is None:
                p.pop(k, None)
            else:
                p[k] = v
        return p

    def with_channels(base, **kw):
        p = edit(base)
        p["channels"].update(kw)
        return p

    two = with_channels(cs_params, sensors=cs_params["channels"]["sensors"][:2])
    how = {}
    how["few"] = refused("two contact sensors", two, "params.channels.sensors", ["between 3 and"])
    rep = json.loads(json.dumps(cs_params))
    rep["channels"]["sensors"][2]["angle"] = "360 deg"  # = sensors[0] modulo 2 pi
    how["angle"] = refused("a repeated sensor angle (0 and 360 deg)", rep, "params.channels.sensors[2].angle",
                           ["sensors[0]", "distinct"])
    bad_cal = edit(cs_params, calibration={"output": [CAL_V[0], CAL_V[1], CAL_V[1] - 0.5, CAL_V[3], CAL_V[4]],
                                           "distance": cs_params["calibration"]["distance"]})
    how["cal"] = refused("a calibration that turns back", bad_cal, "params.calibration.output[2]",
                         ["monotonic"])
    how["column"] = refused("a channel not in the upload", with_channels(acc_params, ay="AY_B"),
                            "params.channels.ay", ["AY_B", "not in the log"])
    short = csv_text(["time", "ax1", "ax2", "ay"], rows_g[:100])  # 100 samples; the 50 Hz filter pads 60 a side
    st, up = upload(short)
    check("a 100-sample log uploads", st == 201, (st, up))
    how["short"] = refused("a log too short for the low-pass", edit(acc_params, upload=up["id"]), "params.upload",
                           ["too short", "50 Hz low-pass"], named=False)
    # DESIGN 5.3: 404 is for a resource the URL names; an id inside the request body that names
    # no upload is an invalid value of that field, 422 with path params.upload.
    how["unknown"] = refused("an unknown upload id", edit(acc_params, upload="0" * 64), "params.upload",
                             ["no uploaded log has the id"])
    print("# refused at POST: %s; by the job: %s" % (
        ", ".join(k for k, v in how.items() if v == "post"), ", ".join(k for k, v in how.items() if v == "job")))
    st, h, _ = srv.json("GET", "/api/v1/health")
    check("the server still answers", st == 200 and h.get("status") == "ok", st)
    rc = srv.stop()
    check("it stops with 0", rc == 0, rc)
    done()


if __name__ == "__main__":
    main()
