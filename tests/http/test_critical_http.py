"""tests/http/test_critical_http.py: issue 16 over HTTP: the critical_speeds kind (its example
from /api/v1/kinds, the result contract of docs/API-results.md 1, its CSV and its batch
summary columns, a refused request), campbell.lateral's critical speeds, the whirl results'
clearance, contact force and warnings (docs/API-results.md 3) and identify.whirl's bit-frame
vector and two-sided spectrum (4). Python 3 standard library only."""
import math
import os
import sys
import time

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import Server, check, done, is_error  # noqa: E402
from test_whirlid_http import accel_rows, csv_text  # noqa: E402


def run(srv, req, label):
    st, j, _ = srv.submit(req, wait=60)
    if not check(label + ": accepted", st in (200, 201) and j and j.get("id"), (st, j)):
        return None, None
    if j["status"] not in ("succeeded", "failed", "cancelled"):
        j = srv.wait_job(j["id"], timeout=120)
    if not check(label + ": succeeds", j and j["status"] == "succeeded", j):
        return None, None
    st, r, _ = srv.json("GET", "/api/v1/jobs/%s/result" % j["id"])
    check(label + ": result 200", st == 200 and isinstance(r, dict), st)
    return j, r


def main():
    srv = Server(workers=2).start()
    st, kinds, _ = srv.json("GET", "/api/v1/kinds")
    row = [k for k in kinds["kinds"] if k["kind"] == "critical_speeds"]
    check("critical_speeds is listed with a params schema and an example",
          len(row) == 1 and "orders" in row[0]["params_schema"]["properties"], row)
    ex = row[0]["example"]
    j, r = run(srv, ex, "critical_speeds example")
    if r:
        wobs = r["wobs"]
        check("one entry per WOB of the example (2), in N", [w["wob_n"] for w in wobs] == [0, 50000],
              [w["wob_n"] for w in wobs])
        ok = True
        for w in wobs:
            for c in w["critical_speeds"]:
                ok &= c["whirl"] in ("forward", "backward") and c["order"] in (1, 3)
                # the definition of a critical speed: order x rpm / 60 is the whirl frequency met
                ok &= abs(c["frequency_hz"] - c["order"] * c["rpm"] / 60.0) <= 1e-9 * c["frequency_hz"]
                ok &= abs(c["band_rpm"][0] - max(0, 0.9 * c["rpm"])) < 1e-6 and \
                    abs(c["band_rpm"][1] - min(250, 1.1 * c["rpm"])) < 1e-6
            ok &= all(a["to_rpm"] < b["from_rpm"] for a, b in zip(w["avoid_bands"], w["avoid_bands"][1:]))
            ok &= all(c["whirl"] != "planar" for c in w["curves"])
        check("every crossing forward/backward, order x rpm/60 = its frequency, band +-10 %, bands disjoint",
              ok and any(w["critical_speeds"] for w in wobs))
        check("headline fields", all(k in r for k in ("first_critical_rpm", "safe_windows", "widest_safe_window_rpm",
                                                     "safe_at_all_wobs")), sorted(r))
        st, hd, body = srv.request("GET", "/api/v1/jobs/%s/result?format=csv" % j["id"])
        lines = body.decode().strip().split("\n")
        n = sum(len(w["critical_speeds"]) for w in wobs)
        check("CSV: header and one row per critical speed (%d)" % n,
              st == 200 and lines[0] == "wob_n,mode,whirl,order,rpm,frequency_hz,band_from_rpm,band_to_rpm"
              and len(lines) == n + 1, (st, lines[:3]))
        # the batch summary shows the headline columns
        st, b, _ = srv.json("POST", "/api/v1/batches", {"jobs": [ex]})
        bid = b.get("id") if isinstance(b, dict) else None
        end = time.time() + 60
        while bid and time.time() < end:
            st, b, _ = srv.json("GET", "/api/v1/batches/" + bid)
            if b.get("status") in ("succeeded", "failed", "cancelled"):
                break
            time.sleep(0.1)
        st, hd, body = srv.request("GET", "/api/v1/batches/%s?format=csv" % bid)
        head = body.decode().split("\n")[0] if st == 200 else ""
        check("batch CSV summary: first_critical_rpm, safe_windows, widest_safe_window_rpm columns",
              all(c in head for c in ("first_critical_rpm", "safe_windows", "widest_safe_window_rpm")), head)
    bad = dict(ex, params=dict(ex["params"], orders=[1, 0]))
    st, e, _ = srv.submit(bad)
    check("orders [1, 0]: 422 at params.orders[1]", st == 422 and is_error(e, "invalid_value", "params.orders[1]"),
          (st, e))

    # campbell.lateral carries the same critical speeds under the same axial load (its default is
    # uniform, as the thesis' tables; critical_speeds' default is distributed, as buckling's)
    camp = dict(ex, kind="campbell.lateral",
                params={"sweep": "rpm", "from": 0, "to": 250, "points": 11, "modes": 4, "wob": "50 kN",
                        "orders": [1, 3], "axial_load": "distributed"})
    j, c = run(srv, camp, "campbell.lateral rpm sweep")
    if c and r:
        # the same crossings; the rpm within the 1e-6 bisection tolerance of either (their rpm
        # grids differ: 11 and 9 samples)
        mine = [(x["mode"], x["whirl"], x["order"]) for x in c["critical_speeds"]]
        theirs = [(x["mode"], x["whirl"], x["order"]) for x in r["wobs"][1]["critical_speeds"]]
        close = all(abs(a["rpm"] - b["rpm"]) <= 3e-6 * b["rpm"]
                    for a, b in zip(c["critical_speeds"], r["wobs"][1]["critical_speeds"]))
        check("campbell.lateral at 50 kN: the same critical speeds as critical_speeds at 50 kN (rpm within 3e-6)",
              mine == theirs and close, (mine[:3], theirs[:3]))

    # whirl.lumped: the thesis case (K_c 1e7 N/m, 5 mm clearance) goes 1 mm into the wall
    wl = {"kind": "whirl.lumped", "params": {
        "mass": "1095 kg", "stiffness": "213124.5 N/m", "damping_ratio": 0.05, "contact_stiffness": "1e7 N/m",
        "clearance": "5 mm", "bit_radius": "100 mm", "friction": 0.3, "rotation_speed": "0.4 Hz",
        "unbalance_force": "1000 N", "duration": "20 s"}}
    j, w = run(srv, wl, "whirl.lumped thesis case")
    if w:
        s = w["simulation"]
        check("clearance_m 0.005 and hole_radius_m 0.105", s["clearance_m"] == 0.005 and
              abs(s["hole_radius_m"] - 0.105) < 1e-12, (s.get("clearance_m"), s.get("hole_radius_m")))
        r_last = math.hypot(s["x_m"][-1], s["y_m"][-1])
        check("contact_force_n per sample: K_c (r - clearance), eq. 5.24",
              len(s["contact_force_n"]) == len(s["time_s"]) and
              abs(s["contact_force_n"][-1] - 1e7 * max(r_last - 0.005, 0)) <= 1e-6 * s["contact_force_n"][-1])
        check("at least 64 samples per whirl cycle (%s)" % s.get("samples_per_whirl_cycle"),
              s["samples_per_whirl_cycle"] >= 64)
        codes = [x["code"] for x in w["warnings"]]
        check("1 mm into a 5 mm clearance (20 %%): warning contact_too_soft (%s)" % codes,
              "contact_too_soft" in codes and s["max_penetration_m"] > 0.1 * 0.005)

    # identify.whirl, accelerometers: backward whirl, 18.5 Hz frequency difference in the bit frame
    rows = accel_rows(470.0, 470.0 / 60.0 - 18.5, 0.0055, 0.0889, 1000.0, 8000, noise=0.3, seed=23)
    st, up, _ = srv.json("POST", "/api/v1/uploads", csv_text(["time", "ax1", "ax2", "ay"], rows),
                         {"Content-Type": "text/csv"})
    j, iw = run(srv, {"kind": "identify.whirl", "params": {
        "upload": up["id"], "method": "accelerometers",
        "channels": {"time": "time", "ax1": "ax1", "ax2": "ax2", "ay": "ay"},
        "accelerometer_radius": "3.5 in", "lowpass": "50 Hz"}}, "identify.whirl accelerometers")
    if iw:
        bf = iw.get("bit_frame") or {}
        check("bit_frame: time_s, x_m_s2, y_m_s2 of one length",
              len(bf.get("time_s", [])) > 100 and len(bf["x_m_s2"]) == len(bf["time_s"]) == len(bf["y_m_s2"]))
        check("orbit: the averaged period's pseudo-trajectory", isinstance(iw.get("orbit"), dict) and
              len(iw["orbit"]["x_m"]) > 8)
        sp = iw.get("spectrum_two_sided") or {}
        f, p = sp.get("frequency_hz", []), sp.get("psd", [])
        peak = f[max(range(len(p)), key=lambda i: p[i] or 0)] if p else None
        df = abs(f[1] - f[0]) if len(f) > 1 else 1
        check("two-sided spectrum: frequencies of both signs, the peak at -18.5 Hz (backward in the bit "
              "frame, got %s, resolution %.3g Hz)" % (peak, df),
              f and min(f) < 0 < max(f) and peak is not None and abs(peak + 18.5) <= 1.5 * df)
        check("warnings is a list", isinstance(iw.get("warnings"), list))
    rc = srv.stop()
    check("it stops with 0", rc == 0, rc)
    done()


if __name__ == "__main__":
    main()
