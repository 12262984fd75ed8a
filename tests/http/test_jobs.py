"""tests/http/test_jobs.py: the job endpoints of the live server (DESIGN 5.3): the envelope
and its links, ?wait=, results and CSV, the cache (also across units), paging, cancel, every
error status with its JSON body, static files and their security headers."""
import json
import re
import socket
import sys
import time
import os

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import Server, axial, heavy, check, done, is_error, AXIAL_HZ, SLOW  # noqa: E402

ISO = re.compile(r"^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d(\.\d+)?Z$")
FIELDS = {"id", "kind", "status", "progress", "cached", "created_at", "started_at",
          "finished_at", "links"}

srv = Server(workers=1).start()
check("first stdout line is 'listening on http://127.0.0.1:PORT'",
      re.match(r"^listening on http://127\.0\.0\.1:\d+$", srv.first_line), srv.first_line)

# ---- the envelope, ?wait= and the result -------------------------------------------------
t0 = time.time()
st, job, _ = srv.submit(axial(), wait=30)
check("POST /api/v1/jobs of a new request is 201", st == 201, st)
check("the job has every field of the envelope", isinstance(job, dict) and FIELDS <= set(job), job)
check("?wait=30 answers once the job has ended", job.get("status") == "succeeded", job)
check("progress of a succeeded job is 1", job.get("progress") == 1, job.get("progress"))
check("cached is false for a new job", job.get("cached") is False, job.get("cached"))
check("times are ISO-8601 UTC", all(ISO.match(job.get(k) or "") for k in
                                    ("created_at", "started_at", "finished_at")), job)
check("created_at <= started_at <= finished_at",
      job["created_at"] <= job["started_at"] <= job["finished_at"], job)
jid = job["id"]
check("links.self and links.result name the job",
      job["links"] == {"self": "/api/v1/jobs/" + jid, "result": "/api/v1/jobs/" + jid + "/result"},
      job["links"])
check("no error field on a succeeded job", "error" not in job, job)
st, again, _ = srv.json("GET", job["links"]["self"])
check("GET links.self is 200 with the same job", st == 200 and again["id"] == jid
      and again["status"] == "succeeded", (st, again))
st, res, hd = srv.json("GET", job["links"]["result"])
check("GET links.result is 200 JSON", st == 200 and hd.get("content-type") == "application/json", st)
hz = [m["frequency_hz"] for m in (res or {}).get("modes", [])]
# tolerance 1e-3: the case file's (the thesis prints 4 significant digits)
check("the result carries thesis Table 3.2's frequencies (rel 1e-3)",
      len(hz) == len(AXIAL_HZ) and all(abs(a - b) <= 1e-3 * b for a, b in zip(hz, AXIAL_HZ)), hz)
st, hd, csv = srv.request("GET", job["links"]["result"] + "?format=csv")
check("?format=csv is 200 text/csv", st == 200 and hd.get("content-type", "").startswith("text/csv"),
      (st, hd.get("content-type")))
lines = csv.decode().strip().split("\n")
check("the CSV has a header and a row per mode at least", len(lines) >= 1 + len(AXIAL_HZ), lines[:3])
st, body, _ = srv.json("GET", job["links"]["result"] + "?format=xml")
check("?format=xml is 400", st == 400 and is_error(body, "bad_request", "format"), (st, body))

# ---- the cache ----------------------------------------------------------------------------
st, same, _ = srv.submit(axial())
check("the same request again is 200 with the same job, cached: true",
      st == 200 and same["id"] == jid and same["cached"] is True, (st, same))
other_units = axial()
other_units["model"]["sections"][0].update(outer_diameter="304.8 mm", length="500 cm")
other_units["model"]["material"]["youngs_modulus"] = "210000 MPa"
st, same, _ = srv.submit(other_units)
check("the same lengths in other units (304.8 mm = 12 in, 500 cm = 5 m) hit the cache",
      st == 200 and same["id"] == jid and same["cached"] is True, (st, same))
labelled = axial()
labelled["label"] = "same request, other label"
st, same, _ = srv.submit(labelled)
check("a label is not part of the cache key", st == 200 and same["id"] == jid, (st, same))
st, new, _ = srv.submit(axial("5.5 m"), wait=30)
check("a different length is a new job (201)", st == 201 and new["id"] != jid, (st, new))
lab = axial("5.25 m")
lab["label"] = "well A-12, run 3"
st, new, _ = srv.submit(lab, wait=30)
check("the label is kept in the job", st == 201 and new.get("label") == "well A-12, run 3", new)

# ---- ?wait on a job that runs longer than the wait; 409 while not finished ---------------
st, slow, _ = srv.submit(heavy(1))
check("a heavy job is accepted", st == 201, (st, slow))
t = time.time()
st, w, _ = srv.submit(heavy(1), wait=0.3)
dt = time.time() - t
check("?wait=0.3 on an unfinished job answers after ~0.3 s with its state",
      st == 200 and w["status"] in ("queued", "running") and 0.25 <= dt < 5, (st, w and w["status"], dt))
st, body, _ = srv.json("GET", slow["links"]["result"])
check("the result of an unfinished job is 409", st == 409 and is_error(body, "not_finished"), (st, body))
st, w, _ = srv.json("GET", slow["links"]["self"] + "?wait=60")
check("GET a job with ?wait=60 answers when it ends", st == 200 and w["status"] == "succeeded", w)
for bad in ("61", "-1", "abc", "nan"):
    st, body, _ = srv.json("POST", "/api/v1/jobs?wait=" + bad, axial())
    check("?wait=%s is 400 naming wait" % bad, st == 400 and is_error(body, "bad_request", "wait"), (st, body))

# ---- concurrency: identical submissions race to one job; waits hold no HTTP thread -------
import threading  # noqa: E402

race = axial("5.0625 m")
answers = []


def racer():
    answers.append(srv.submit(race)[:2])


threads = [threading.Thread(target=racer) for _ in range(8)]
for t in threads:
    t.start()
for t in threads:
    t.join()
codes = sorted(a[0] for a in answers)
check("eight identical submissions at once make one job: one 201, seven 200",
      codes == [200] * 7 + [201] and len({a[1]["id"] for a in answers}) == 1, codes)
st, slow2, _ = srv.submit(heavy(4))
waits = []


def waiter():
    t = time.time()
    st_, j_, _ = srv.json("GET", "/api/v1/jobs/" + slow2["id"] + "?wait=2")
    waits.append((st_, time.time() - t))


threads = [threading.Thread(target=waiter) for _ in range(10)]
for t in threads:
    t.start()
time.sleep(0.3)
t = time.time()
st, h, _ = srv.json("GET", "/api/v1/health")
dt = time.time() - t
for t in threads:
    t.join()
check("ten waiting connections (more than the 4 HTTP threads) do not block other requests",
      st == 200 and dt < 1.2, (st, dt))  # a blocked pool would hold it ~1.7 s (the 2 s waits)
check("every waiting connection is answered", len(waits) == 10 and all(w[0] == 200 for w in waits), waits)
srv.json("DELETE", "/api/v1/jobs/" + slow2["id"])

# ---- paging -------------------------------------------------------------------------------
ids = []
for i in range(5):
    st, j, _ = srv.submit(axial("%.3f m" % (6 + i * 0.125)))
    ids.append(j["id"])
st, j, _ = srv.json("GET", "/api/v1/jobs/" + ids[-1] + "?wait=60")
seen, path, pages = [], "/api/v1/jobs?limit=2", 0
while path and pages < 20:
    st, page, _ = srv.json("GET", path)
    if st != 200:
        break
    pages += 1
    check("page %d has at most 2 jobs" % pages, len(page["jobs"]) <= 2, len(page["jobs"]))
    seen += [x["id"] for x in page["jobs"]]
    path = "/api/v1/jobs?limit=2&before=" + page["next"] if page["next"] else None
st, full, _ = srv.json("GET", "/api/v1/jobs?limit=500")
all_ids = [x["id"] for x in full["jobs"]]
check("paging visits every job once, newest first", seen == all_ids and len(set(seen)) == len(seen), (seen, all_ids))
check("the newest five are the last five submitted, newest first", all_ids[:5] == ids[::-1], (all_ids[:5], ids))
times = [x["created_at"] for x in full["jobs"]]
check("created_at never increases down the list", times == sorted(times, reverse=True), times)
st, f, _ = srv.json("GET", "/api/v1/jobs?kind=modal.axial&status=succeeded")
check("kind and status filter the list", st == 200 and f["jobs"] and
      all(x["kind"] == "modal.axial" and x["status"] == "succeeded" for x in f["jobs"]), f)
st, f, _ = srv.json("GET", "/api/v1/jobs?kind=buckling")
check("a kind with no jobs lists none", st == 200 and f["jobs"] == [] and f["next"] is None, f)
for q, name in (("limit=0", "limit"), ("limit=501", "limit"), ("limit=2.5", "limit"),
                ("status=done", "status"), ("before=jffff", "before"), ("before=../x", "before")):
    st, body, _ = srv.json("GET", "/api/v1/jobs?" + q)
    check("GET /api/v1/jobs?%s is 400 naming %s" % (q, name), st == 400 and is_error(body, "bad_request", name), (st, body))

# ---- cancel -------------------------------------------------------------------------------
st, run, _ = srv.submit(heavy(2))
st, queued, _ = srv.submit(heavy(3))
srv.wait_job(run["id"], states=("running",), timeout=30)
st, c, _ = srv.json("DELETE", "/api/v1/jobs/" + queued["id"])
check("DELETE a queued job is 200 and it is cancelled", st == 200 and c["status"] == "cancelled", (st, c))
check("a cancelled job says why", c.get("error", {}).get("code") == "cancelled", c)
kids_before = srv.wait_children()
st, c, _ = srv.json("DELETE", "/api/v1/jobs/" + run["id"])
check("DELETE a running job is 200 and it is cancelled", st == 200 and c["status"] == "cancelled", (st, c))
time.sleep(0.5)
kids = [k for k in srv.children() if k in kids_before]
check("the worker process of the cancelled job is gone", kids_before and not kids, (kids_before, kids))
st, j, _ = srv.json("GET", "/api/v1/jobs/" + run["id"])
check("it stays cancelled (its worker does not overwrite it)", j["status"] == "cancelled", j)
st, body, _ = srv.json("DELETE", "/api/v1/jobs/" + run["id"])
check("DELETE an ended job is 409", st == 409 and is_error(body, "conflict"), (st, body))
st, body, _ = srv.json("GET", "/api/v1/jobs/" + run["id"] + "/result")
check("the result of a cancelled job is 409", st == 409 and is_error(body), (st, body))
st, j, _ = srv.submit(heavy(3))
check("a cancelled request submitted again is a new job", st == 201 and j["id"] != queued["id"], (st, j))
srv.json("DELETE", "/api/v1/jobs/" + j["id"])

# ---- errors: each one as {"error":{code, message, path?}} ----------------------------------
def bad(mutate):
    r = axial("7.77 m")
    mutate(r)
    return r


def sec0(**kw):
    return lambda r: r["model"]["sections"][0].update(**kw)


st, hd, body = srv.request("POST", "/api/v1/jobs", b'{"kind": "modal.axial", ', {"Content-Type": "application/json"})
check("malformed JSON is 400 invalid_json", st == 400 and is_error(json.loads(body), "invalid_json"), (st, body))
st, hd, body = srv.request("POST", "/api/v1/jobs", b'{"kind": NaN}', {"Content-Type": "application/json"})
check("a bare NaN is malformed JSON (400)", st == 400 and is_error(json.loads(body), "invalid_json"), (st, body))
for name, mutate, code, path in [
    ("unknown field", sec0(colour="red"), "unknown_field", "model.sections[0].colour"),
    ("unknown top-level field", lambda r: r.update(priority=1), "unknown_field", "priority"),
    ("unknown kind", lambda r: r.update(kind="modal.banana"), "unknown_kind", "kind"),
    ("NaN length", sec0(length="NaN m"), None, "model.sections[0].length"),
    ("negative length", sec0(length="-5 m"), None, "model.sections[0].length"),
    ("inner >= outer diameter", sec0(inner_diameter="12 in"), None, "model.sections[0].inner_diameter"),
    ("unknown unit", sec0(length="5 furlong"), "unknown_unit", "model.sections[0].length"),
    ("wrong dimension", sec0(length="5 kg"), "wrong_dimension", "model.sections[0].length"),
    ("modes past the limit", lambda r: r["params"].update(modes=100000), None, "params.modes"),
]:
    st, body, _ = srv.submit(bad(mutate))
    check("%s is 422 with error.path %s" % (name, path),
          st == 422 and is_error(body, code, path), (st, body))
line, head = srv.raw_head_only("POST", "/api/v1/jobs", {"Content-Type": "application/json",
                                                       "Content-Length": str((1 << 20) + 1)})
check("a declared body past 1 MiB is 413 before it is read", " 413 " in line, line)
check("the 413 carries the error body", b'"code":"too_large"' in head, head[-200:])
line = srv.chunked_post("/api/v1/jobs", "application/json", (1 << 20) + 4096)
check("a chunked body past 1 MiB is 413 (no Content-Length to trust)", " 413 " in line, line)
st, hd, body = srv.request("POST", "/api/v1/jobs", json.dumps(axial()), {"Content-Type": "text/plain"})
check("a JSON endpoint refuses text/plain with 415", st == 415 and is_error(json.loads(body), "unsupported_media_type"), (st, body))
st, hd, body = srv.request("POST", "/api/v1/jobs", json.dumps(axial()),
                           {"Content-Type": "application/x-www-form-urlencoded"})
check("a JSON endpoint refuses a form with 415", st == 415, st)
st, hd, body = srv.request("POST", "/api/v1/jobs", json.dumps(axial()), {"Content-Type": "application/json; charset=utf-8"})
check("application/json with a charset is accepted", st == 200, (st, body[:200]))
st, hd, body = srv.request("POST", "/api/v1/jobs", json.dumps(axial()))
check("a missing Content-Type is accepted as JSON", st == 200, (st, body[:200]))
for method, path, code in [("GET", "/api/v1/jobs/j0123456789abcdef01234567", 404),
                           ("GET", "/api/v1/jobs/j0123456789abcdef01234567/result", 404),
                           ("DELETE", "/api/v1/jobs/j0123456789abcdef01234567", 404),
                           ("GET", "/api/v1/jobs/" + jid + "/nothing", 404),
                           ("GET", "/api/v1/nothing", 404),
                           ("GET", "/nothing.html", 404),
                           ("GET", "/static/../../etc/passwd", 404),
                           ("GET", "/..%2f..%2fetc%2fpasswd", 404),
                           ("GET", "/api/v1/jobs/J-UPPER", 404),
                           ("PUT", "/api/v1/jobs", 405),
                           ("DELETE", "/api/v1/kinds", 405),
                           ("POST", "/api/v1/health", 405),
                           ("PATCH", "/api/v1/jobs/" + jid, 405),
                           ("GET", "/api/v1/uploads", 405)]:
    st, hd, body = srv.request(method, path)
    try:
        parsed = json.loads(body)
    except ValueError:
        parsed = None
    check("%s %s is %d with the error body" % (method, path, code), st == code and is_error(parsed), (st, body[:200]))
    if code == 405:
        check("405 for %s %s says what is allowed" % (method, path), "allow" in hd and method not in hd["allow"], hd.get("allow"))
st, hd, body = srv.request("GET", "/" + "a" * 5000)
check("a very long path is 404 (or 414), not a crash", st in (404, 414), st)

# ---- kinds, health, static files ---------------------------------------------------------
st, kinds, _ = srv.json("GET", "/api/v1/kinds")
names = [k["kind"] for k in (kinds or {}).get("kinds", [])]
check("GET /api/v1/kinds lists modal.axial", st == 200 and "modal.axial" in names, names)
for k in (kinds or {}).get("kinds", [])[:3]:
    st, j, _ = srv.submit(k["example"], wait=30)
    check("the example request of %s is accepted and succeeds" % k["kind"],
          st in (200, 201) and j["status"] == "succeeded", (st, j))
st, h, _ = srv.json("GET", "/api/v1/health")
check("health is ok with a version and queue counts",
      st == 200 and h["status"] == "ok" and isinstance(h["version"], str) and
      all(isinstance(h["queue"].get(k), int) for k in ("queued", "running", "succeeded", "failed", "cancelled")), h)
check("health counts the cancelled jobs", h["queue"]["cancelled"] >= 2, h)
for path, ctype in (("/", "text/html"), ("/index.html", "text/html"), ("/app.js", "text/javascript"),
                    ("/style.css", "text/css")):
    st, hd, body = srv.request("GET", path)
    check("GET %s is 200 %s" % (path, ctype), st == 200 and hd.get("content-type", "").startswith(ctype) and body, (st, hd.get("content-type")))
    check("GET %s has CSP, nosniff and frame headers" % path,
          "default-src 'self'" in hd.get("content-security-policy", "") and
          hd.get("x-content-type-options") == "nosniff" and hd.get("x-frame-options") == "DENY", hd)
st, hd, body = srv.request("HEAD", "/")
check("HEAD / is 200 without a body", st == 200 and body == b"", (st, body[:50]))
st, hd, body = srv.request("GET", "/api/v1/health")
check("API answers carry the security headers too", hd.get("x-content-type-options") == "nosniff" and
      "content-security-policy" in hd, hd)

# ---- hostile bytes, then the server still answers ------------------------------------------
for junk in (b"GARBAGE\r\n\r\n", b"GET / HTTP/1.1\r\nContent-Length: -5\r\n\r\n",
             b"POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Length: 99999999999999999999\r\n\r\n",
             b"\x00\xff" * 100 + b"\r\n\r\n"):
    s = socket.create_connection(("127.0.0.1", srv.port), timeout=5)
    try:
        s.sendall(junk)
        s.recv(4096)
    except OSError:
        pass
    s.close()
st, hd, body = srv.request("GET", "/api/v1/x%0aevent=forged%22")
check("a percent-encoded newline in a path is 400 (control characters in paths are refused, issue 19)", st == 400, st)
st, h, _ = srv.json("GET", "/api/v1/health")
check("the server still answers after every bad request", st == 200 and h["status"] == "ok", st)
# the request line is logged when the connection completes: give a slow build a moment
end = time.time() + 2 * SLOW
log = srv.log_text()
while 'path="/api/v1/x?event=forged?"' not in log and time.time() < end:
    time.sleep(0.05)
    log = srv.log_text()
check("the log has one line per request with method, path, status and ms",
      re.search(r'event=request method=GET path="/api/v1/health" status=200 ms=\d', log), log[-500:])
check("the log cannot be forged through a path (no line starts with event=forged)",
      not any(ln.startswith("event=forged") or "event=forged\"" in ln for ln in log.splitlines()) and
      'path="/api/v1/x?event=forged?"' in log, [ln for ln in log.splitlines() if "forged" in ln])
check("the log has job state changes", re.search(r"event=job id=j\w+ kind=modal.axial status=succeeded", log), log[-500:])
rc = srv.stop()
check("SIGTERM stops it with status 0", rc == 0, rc)
done()
