"""tests/http/test_openapi.py: GET /api/v1/openapi.json and GET /api/v1/jobs/{id}/request
(issue 16, docs/API-results.md 6). The document is checked by an independent validator (the
npm package @seriousme/openapi-schema-validator, pinned in package-lock.json, through
tests/http/openapi_validate.mjs); every kind's example request, the canonical request its
job ran and its actual result are validated (Ajv, JSON Schema 2020-12) against the document's
schemas for that kind. Python 3 standard library and node."""
import json
import os
import subprocess
import sys
import tempfile

sys.dont_write_bytecode = True
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from drilldyn_http import Server, check, done  # noqa: E402
from test_whirlid_http import accel_rows, csv_text  # noqa: E402

TOP = os.path.dirname(os.path.dirname(HERE))


def main():
    srv = Server(workers=2).start()
    st, hd, body = srv.request("GET", "/api/v1/openapi.json")
    doc = json.loads(body) if st == 200 else {}
    check("GET /api/v1/openapi.json: 200 application/json, OpenAPI 3.1",
          st == 200 and hd.get("content-type", "").startswith("application/json") and
          doc.get("openapi", "").startswith("3.1"), st)
    st, kinds, _ = srv.json("GET", "/api/v1/kinds")
    names = [k["kind"] for k in kinds["kinds"]]
    schemas = doc.get("components", {}).get("schemas", {})
    check("every kind of /api/v1/kinds has params, request and result schemas in the document",
          all("%s.%s" % (n, w) in schemas for n in names for w in ("params", "request", "result")), names)
    check("the params schemas are those of /api/v1/kinds",
          all({k: v for k, v in kd["params_schema"].items() if k != "$schema"} == schemas.get(kd["kind"] + ".params")
              for kd in kinds["kinds"]))
    # uploads for the kinds that read a log
    rows = accel_rows(470.0, 470.0 / 60.0 - 18.5, 0.0055, 0.0889, 1000.0, 4000, noise=0.3, seed=23)
    st, acc, _ = srv.json("POST", "/api/v1/uploads", csv_text(["time", "ax1", "ax2", "ay"], rows),
                          {"Content-Type": "text/csv"})
    import math
    surf = "time,hookload,disp\n" + "".join(
        "%.4f,%.6g,%.6g\n" % (i * 1e-3, 2e5 + 2e4 * math.sin(2 * math.pi * 1.7 * i * 1e-3),
                              1e-3 * math.sin(2 * math.pi * 1.7 * i * 1e-3 - 0.3)) for i in range(4000))
    st, sup, _ = srv.json("POST", "/api/v1/uploads", surf, {"Content-Type": "text/csv"})
    tmp = tempfile.mkdtemp(prefix="drilldyn-openapi-")
    with open(os.path.join(tmp, "openapi.json"), "w") as f:
        json.dump(doc, f)
    ncase = 0

    def case(schema, value, label):
        nonlocal ncase
        ncase += 1
        with open(os.path.join(tmp, "case-%03d.json" % ncase), "w") as f:
            json.dump({"schema": schema, "value": value, "label": label}, f)

    for kd in kinds["kinds"]:
        name, ex = kd["kind"], json.loads(json.dumps(kd["example"]))
        case(name + ".request", ex, name + " example request")
        if name == "identify.whirl":
            ex["params"]["upload"] = acc["id"]
            ex["params"]["channels"] = {"time": "time", "ax1": "ax1", "ax2": "ax2", "ay": "ay"}
            ex["params"].pop("calibration", None)
        elif name == "identify.surface":
            ex["params"]["upload"] = sup["id"]
            ex["params"]["channels"] = {"time": "time", "force": "hookload", "displacement": "disp"}
        st, j, _ = srv.submit(ex, wait=60)
        if st in (200, 201) and j["status"] not in ("succeeded", "failed", "cancelled"):
            j = srv.wait_job(j["id"], timeout=120)
        if not check("%s: the example runs" % name, st in (200, 201) and j and j["status"] == "succeeded",
                     (st, j)):
            continue
        st, r, _ = srv.json("GET", "/api/v1/jobs/%s/result" % j["id"])
        case(name + ".result", r, name + " result")
        st, q, _ = srv.json("GET", "/api/v1/jobs/%s/request" % j["id"])
        # whirl.kinematics folds hole_radius into whirl_radius (the canonical form of the path)
        props = set(kd["params_schema"].get("properties", {})) - ({"hole_radius"} if name == "whirl.kinematics" else set())
        check("%s: GET /jobs/{id}/request: the canonical request, every param named" % name,
              st == 200 and q.get("kind") == name and props <= set(q.get("params", {})),
              (st, sorted(props - set(q.get("params", {}) if isinstance(q, dict) else []))))
        case(name + ".request", q, name + " canonical request")
    # the defaults a request did not give are named in the canonical request
    st, j, _ = srv.submit({"kind": "modal.axial", "model": {"sections": [
        {"name": "dp", "length": "300 m", "outer_diameter": "5 in", "inner_diameter": "4.276 in"}]},
        "params": {"modes": 2}}, wait=60)
    st, q, _ = srv.json("GET", "/api/v1/jobs/%s/request" % j["id"])
    mat = q["model"]["sections"][0]["material"] if st == 200 else {}
    check("no material given: the canonical request names steel, 7850 kg/m3, 210 GPa (%s)" % mat,
          mat.get("density") == 7850 and mat.get("youngs_modulus") == 210e9)
    st, e, _ = srv.json("GET", "/api/v1/jobs/abc123/request")
    check("an unknown job's request: 404", st == 404, st)
    p = subprocess.run(["node", os.path.join(HERE, "openapi_validate.mjs"), tmp], cwd=TOP,
                       capture_output=True, text=True, timeout=300)
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith(("ok - ", "not ok - "))]
    for ln in lines:
        check(ln.split(" - ", 1)[1], ln.startswith("ok - "))
    check("the validator ran every case (%d + the document; exit %d%s)" % (ncase, p.returncode,
          (": " + p.stderr.strip()[-400:]) if p.returncode and p.stderr else ""),
          len(lines) == ncase + 1 and p.returncode in (0, 1))
    rc = srv.stop()
    check("it stops with 0", rc == 0, rc)
    done()


if __name__ == "__main__":
    main()
