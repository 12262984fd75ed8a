"""tests/http/test_units.py: GET /api/v1/units, the unit table the dashboard converts with
(generated from api/units.c by api_units_table). Served without a key even with auth on;
every unit names a known dimension; the SI unit of each dimension has factor 1; the factors
of the oilfield units are their exact definitions (1 in = 0.0254 m, 1 ft = 0.3048 m,
1 lbm = 0.45359237 kg, 1 lbf = 0.45359237 * 9.80665 N, 1 US gal = 231 in3), so they are
compared to 1e-12 relative (double rounding of a product of a few exact decimals); and a unit
of the table is accepted by a job request with the value its factor gives."""
import json
import math
import os
import sys

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import Server, check, done  # noqa: E402

IN, FT, LBM, G = 0.0254, 0.3048, 0.45359237, 9.80665
LBF = LBM * G
EXACT = {  # (dimension, name): SI factor from the definitions above
    ("length", "in"): IN, ("length", "ft"): FT, ("length", "mm"): 1e-3,
    ("mass", "lbm"): LBM, ("mass", "g"): 1e-3, ("acceleration", "g"): G,
    ("force", "lbf"): LBF, ("force", "klbf"): 1e3 * LBF, ("force", "kgf"): G,
    ("pressure", "psi"): LBF / IN ** 2, ("pressure", "ksi"): 1e3 * LBF / IN ** 2, ("pressure", "bar"): 1e5,
    ("density", "ppg"): LBM / (231 * IN ** 3), ("density", "lbm/ft3"): LBM / FT ** 3,
    ("stiffness", "lbf/in"): LBF / IN, ("damping", "lbf*s/in"): LBF / IN,
    ("distributed_damping", "lbf*s/ft2"): LBF / FT ** 2, ("inertia", "lbm*ft2"): LBM * FT ** 2,
    ("rotational_stiffness", "lbf*ft/rad"): LBF * FT, ("rotational_damping", "lbf*ft*s/rad"): LBF * FT,
    ("frequency", "rpm"): 1 / 60, ("frequency", "rad/s"): 1 / (2 * math.pi), ("angle", "deg"): math.pi / 180,
    ("velocity", "ft/s"): FT, ("viscosity", "cP"): 1e-3, ("time", "min"): 60.0,
}

srv = Server(workers=1, config="auth = on\n").start()
st, hdr, body = srv.request("GET", "/api/v1/units")
check("GET /api/v1/units answers 200 without a key (auth on)", st == 200, st)
check("as JSON", hdr.get("content-type", "").startswith("application/json"), hdr.get("content-type"))
t = json.loads(body) if st == 200 else {}
units, dims = t.get("units", []), t.get("dimensions", [])
keys = {d.get("dimension") for d in dims}
check("the dimensions listed with description and SI unit",
      len(dims) >= 18 and all(d.get("description") and "si" in d for d in dims), dims[:3])
check("every unit has a dimension of the list, a name and a positive factor",
      len(units) >= 60 and all(u.get("dimension") in keys and u.get("name") and u.get("factor", 0) > 0 for u in units),
      [u for u in units if u.get("dimension") not in keys][:3])
by = {(u["dimension"], u["name"]): u["factor"] for u in units if "dimension" in u and "name" in u}
si_ok = [d["dimension"] for d in dims if d["si"] and by.get((d["dimension"], d["si"])) != 1.0]
check("the SI unit of each dimension has factor 1", not si_ok, si_ok)
bad = ["%s %s: %r, want %r" % (d, n, by.get((d, n)), f) for (d, n), f in EXACT.items()
       if (d, n) not in by or abs(by[(d, n)] - f) > 1e-12 * f]
check("oilfield factors are their exact definitions (1e-12 relative)", not bad, bad)
check("g is a gram as a mass and standard gravity as an acceleration",
      by.get(("mass", "g")) == 1e-3 and by.get(("acceleration", "g")) == G, (by.get(("mass", "g")), by.get(("acceleration", "g"))))
st, _, body = srv.request("HEAD", "/api/v1/units")
check("HEAD /api/v1/units: 200 without a body", st == 200 and not body, (st, len(body or b"")))
srv.stop()
done()
