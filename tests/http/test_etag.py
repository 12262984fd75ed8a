#!/usr/bin/env python3
"""tests/http/test_etag.py: cached GET of a result (issue 18): every result answer carries an
ETag and Cache-Control "private, no-cache"; If-None-Match with that tag (alone, weak, in a list,
or "*") is 304 with no body and the same tag, any other tag 200; JSON and CSV have their own
tags; HEAD gives the headers without the body; hot answers are byte for byte the stored result;
the tag of a job's result survives a restart (it is the job id and the API version, so a client
keeps its copy across restarts and a new engine version is a new tag); a job with no result yet
answers 409 without a tag. RFC 9110 sec. 8.8.3 and 13.1.2 are the reference.
Large results: an identify.surface job on a 160 000-sample log has a JSON result over 4 MiB;
its JSON answer is thinned below 4 MiB (every k-th sample and the last, the three series kept
aligned, each kept value exactly the full result's at the same index, "decimated" telling
stride, points, samples, series and the ?full=1 link), ?full=1 answers every sample, and the
CSV table has a row per sample. Python 3 standard library only."""
import json
import math
import os
import sys

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import Server, axial, check, done, heavy  # noqa: E402


# the Table 3.1 string of test_surface_http.py (lengths, outer radii in inches)
LEN = [5, 5, 200, 200, 50, 40, 30]
RO = [6.0, 4.0, 2.5, 3.0, 4.0, 4.5, 5.5]
MODEL = {
    "material": {"youngs_modulus": "210 GPa", "shear_modulus": "81 GPa", "density": "7800 kg/m3",
                 "poisson_ratio": 0.3},
    "sections": [{"name": "s%d" % (i + 1), "length": "%d m" % LEN[i], "outer_diameter": "%g in" % (2 * RO[i]),
                  "inner_diameter": "2.8 in"} for i in range(7)],
    "components": [{"type": "sensor", "name": "surface", "at": "10 m"}],
    "top": {"axial": {"mass": "23765 kg", "stiffness": "1e7 N/m", "damping": "40000 N*s/m"}},
    "bit": {"axial": "free"},
    "damping": {"model": "viscous", "coefficient": "100 N*s/m2"},
}
N_LARGE = 160000


def large(srv):
    """A result over 4 MiB: thinned JSON, ?full=1 whole, CSV whole."""
    rows = "".join("%.4f,%.3f,%.9f\n" % (i * 5e-4, 2.0e5 + 3.0e4 * math.sin(2 * math.pi * 1.385 * i * 5e-4),
                                          1e-4 * math.sin(2 * math.pi * 1.385 * i * 5e-4 + 0.3))
                   for i in range(N_LARGE))
    st, up, _ = srv.json("POST", "/api/v1/uploads", "time,hookload,disp\n" + rows, {"Content-Type": "text/csv"})
    if not check("a %d-sample surface log uploads" % N_LARGE, st == 201 and up, (st, up)):
        return
    req = {"kind": "identify.surface", "model": MODEL,
           "params": {"upload": up["id"], "sensor": "surface", "field": "axial",
                      "channels": {"time": "time", "force": "hookload", "displacement": "disp"}}}
    st, j, _ = srv.submit(req, wait=60)
    if j and j.get("status") not in ("succeeded", "failed", "cancelled"):
        j = srv.wait_job(j["id"], timeout=120)
    if not check("identify.surface on it succeeds", j and j.get("status") == "succeeded", j):
        return
    url = "/api/v1/jobs/%s/result" % j["id"]
    st, hf, fb = srv.request("GET", url + "?full=1")
    full = json.loads(fb)
    n = len(full.get("time_s", []))
    check("?full=1: every sample (%d), over 4 MiB (%d bytes)" % (n, len(fb)),
          st == 200 and n == N_LARGE and len(fb) > (4 << 20) and "decimated" not in full, (st, n, len(fb)))
    st, hd, db = srv.request("GET", url)
    thin = json.loads(db)
    d = thin.get("decimated", {})
    k = d.get("stride", 0)
    check("the JSON answer is under 4 MiB (%d bytes) and says it is decimated" % len(db),
          st == 200 and len(db) < (4 << 20) and k >= 2 and d.get("samples") == N_LARGE and
          d.get("full") == url + "?full=1" and
          sorted(d.get("series", [])) == ["bit_displacement", "bit_force", "time_s"], (st, len(db), d))
    idx = list(range(0, N_LARGE, k)) if k else []
    if idx and idx[-1] != N_LARGE - 1:
        idx.append(N_LARGE - 1)
    same = k and all(len(thin[s]) == len(idx) == d.get("points") and thin[s] == [full[s][i] for i in idx]
                     for s in ("time_s", "bit_force", "bit_displacement"))
    check("every k-th sample and the last, exactly the full result's, series aligned", same)
    check("at most 20 000 points a series", k and len(thin["time_s"]) <= 20000, k and len(thin["time_s"]))
    others = {key: v for key, v in full.items() if key not in ("time_s", "bit_force", "bit_displacement")}
    check("the other fields are the full result's", all(thin.get(key) == v for key, v in others.items()))
    check("the thinned, full and CSV answers have three different tags",
          len({hd.get("etag"), hf.get("etag"), srv.request("GET", url + "?format=csv")[1].get("etag")}) == 3)
    st, _, csv = srv.request("GET", url + "?format=csv")
    lines = csv.decode().strip().split("\n")
    check("the CSV table has a row per sample", st == 200 and len(lines) == N_LARGE + 1, (st, len(lines)))
    st, _, b = srv.request("GET", url + "?full=2")
    check("?full=2 is 400 naming full", st == 400 and b'"full"' in b, (st, b[:200]))


def main():
    srv = Server(workers=1).start()
    st, j, _ = srv.submit(axial(), wait=60)
    check("a job succeeds", st in (200, 201) and j and j.get("status") == "succeeded", (st, j))
    url = "/api/v1/jobs/%s/result" % j["id"]
    st, h, body = srv.request("GET", url)
    tag = h.get("etag", "")
    check("the result is 200 with an ETag", st == 200 and tag.startswith('"') and tag.endswith('"') and
          len(tag) > 2 and " " not in tag, (st, h))
    check("Cache-Control: private, no-cache (revalidated, not no-store)",
          h.get("cache-control") == "private, no-cache", h.get("cache-control"))
    check("the body is the result JSON", st == 200 and isinstance(json.loads(body), dict))
    st2, h2, body2 = srv.request("GET", url)
    check("a hot answer is byte for byte the first, with the same tag", st2 == 200 and body2 == body and
          h2.get("etag") == tag and h2.get("content-type") == h.get("content-type"), (st2, h2))
    check("and keeps the security headers", h2.get("x-content-type-options") == "nosniff", h2)

    for label, inm in (("the tag", tag), ("the weak tag", "W/" + tag), ("a list holding the tag", '"x1", ' + tag),
                       ("*", "*")):
        st, hh, b = srv.request("GET", url, headers={"If-None-Match": inm})
        check("If-None-Match %s is 304 with no body and the tag" % label,
              st == 304 and b == b"" and hh.get("etag") == tag, (st, hh, b[:80]))
    st, hh, b = srv.request("GET", url, headers={"If-None-Match": '"%s-other"' % j["id"]})
    check("another tag is 200 with the body", st == 200 and b == body, (st, hh))
    st, hh, b = srv.request("GET", url, headers={"If-None-Match": tag[:-2] + '"'})
    check("a prefix of the tag is not the tag (200)", st == 200 and b == body, st)

    st, hc, csv = srv.request("GET", url + "?format=csv")
    ctag = hc.get("etag", "")
    check("CSV has its own tag", st == 200 and ctag and ctag != tag and b"," in csv, (st, hc, csv[:60]))
    st, hh, b = srv.request("GET", url + "?format=csv", headers={"If-None-Match": ctag})
    check("If-None-Match on CSV is 304", st == 304 and b == b"", st)
    st, hh, b = srv.request("GET", url + "?format=csv", headers={"If-None-Match": tag})
    check("the JSON tag does not match the CSV answer (200)", st == 200 and b == csv, st)

    st, hh, b = srv.request("HEAD", url)
    check("HEAD: 200, the tag, no body", st == 200 and hh.get("etag") == tag and b == b"", (st, hh))

    st, hh, b = srv.request("GET", "/api/v1/jobs/j00000000000000000000000/result",
                            headers={"If-None-Match": "*"})
    check("an unknown job is 404 even with If-None-Match: *", st == 404, st)
    st, jh, _ = srv.submit(heavy(18.385))
    if st in (200, 201) and jh.get("status") in ("queued", "running"):
        st, hh, b = srv.request("GET", "/api/v1/jobs/%s/result" % jh["id"])
        check("a job with no result yet is 409 without a tag", st == 409 and "etag" not in hh, (st, hh))
        srv.request("DELETE", "/api/v1/jobs/%s" % jh["id"])

    large(srv)

    srv.stop()
    srv.start()
    st, hh, b = srv.request("GET", url, headers={"If-None-Match": tag})
    check("after a restart (cache empty) the same tag is 304", st == 304 and hh.get("etag") == tag, (st, hh))
    st, hh, b = srv.request("GET", url)
    check("and the body is the same bytes", st == 200 and b == body, st)
    srv.stop()
    check("the server log has no sanitizer report", "Sanitizer" not in srv.log_text())
    done()


if __name__ == "__main__":
    main()
