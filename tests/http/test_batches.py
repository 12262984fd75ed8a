"""tests/http/test_batches.py: batches against the live server (DESIGN 5.3, 5.6): a jobs array
and a CSV sweep over a base request, progress and job states, the CSV summary with its
headline columns, the cache across batches and single jobs, every error with its path, a
10 000-case batch in one request, fair scheduling (single jobs and a later small batch are
not starved by it), its own queue limit apart from queue_max, cancelling a batch."""
import os
import sys
import time

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import Server, axial, check, done, is_error, AXIAL_HZ  # noqa: E402

srv = Server(workers=1, config="queue_max = 5\nbatch_queue_max = 10005\n").start()


def wait_batch(bid, timeout=40):
    end = time.time() + timeout
    b = None
    while time.time() < end:
        st, b, _ = srv.json("GET", "/api/v1/batches/" + bid)
        if st == 200 and b["status"] in ("succeeded", "failed", "cancelled"):
            return b
        time.sleep(0.1)
    return b


def csv_rows(text):
    lines = text.decode().strip().split("\n")
    head = lines[0].split(",")
    return head, [dict(zip(head, ln.split(","))) for ln in lines[1:]]


# ---- a jobs array: new jobs, a cached one, progress, states -------------------------------
st, single, _ = srv.submit(axial(), wait=30)
check("a single job runs first (to be found by the batch)", st == 201 and single["status"] == "succeeded", single)
reqs = [axial(length_m="6.5 m"), axial(), axial(length_m="7.25 m", modes=3), axial(length_m="6.5 m")]
st, b, _ = srv.json("POST", "/api/v1/batches", {"jobs": reqs, "label": "four cases"})
check("POST /api/v1/batches with a jobs array is 201", st == 201, (st, b))
check("the batch has id, status, progress, total, counts, jobs and links",
      isinstance(b, dict) and {"id", "status", "progress", "total", "counts", "jobs", "links"} <= set(b), b)
check("total is the number of cases and the label is kept", b["total"] == 4 and b.get("label") == "four cases", b)
check("the case identical to the succeeded single job is that job, cached",
      b["jobs"][1]["id"] == single["id"] and b["jobs"][1]["cached"] is True and b["jobs"][1]["status"] == "succeeded",
      b["jobs"][1])
check("identical cases inside the batch share one job",
      b["jobs"][3]["id"] == b["jobs"][0]["id"] and b["jobs"][3]["cached"] is True, b["jobs"])
check("the batch counts its cached cases", b["cached"] == 2, b.get("cached"))
check("jobs are listed in case order with their index", [j["index"] for j in b["jobs"]] == [0, 1, 2, 3], b["jobs"])
bid = b["id"]
fin = wait_batch(bid)
check("the batch ends succeeded with progress 1 and every job succeeded",
      fin["status"] == "succeeded" and fin["progress"] == 1 and fin["counts"]["succeeded"] == 4, fin)
st, j, _ = srv.json("GET", "/api/v1/jobs/" + fin["jobs"][2]["id"])
check("a batch job is an ordinary job at /api/v1/jobs/{id}", st == 200 and j["status"] == "succeeded", (st, j))
st, hd, body = srv.request("GET", "/api/v1/batches/%s?format=csv" % bid)
check("?format=csv is 200 text/csv", st == 200 and hd.get("content-type", "").startswith("text/csv"), (st, hd))
head, rows = csv_rows(body)
check("the summary has index, job_id, kind, status, cached, the modal headlines and error",
      head == ["index", "job_id", "kind", "status", "cached", "first_frequency_hz", "modes_found", "error"], head)
check("one summary row per case", len(rows) == 4 and [r["index"] for r in rows] == ["0", "1", "2", "3"], rows)
# the base case is thesis Table 3.2 (rel 1e-3 as in test_jobs.py)
f1 = float(rows[1]["first_frequency_hz"])
check("the base case's first frequency is thesis Table 3.2's (rel 1e-3)",
      abs(f1 - AXIAL_HZ[0]) <= 1e-3 * AXIAL_HZ[0], f1)
check("modes_found follows each case's params.modes", rows[1]["modes_found"] == "7" and rows[2]["modes_found"] == "3", rows)
# a longer top section lowers the first axial frequency (more mass on the same hook spring)
check("a longer first section gives a lower first frequency",
      float(rows[2]["first_frequency_hz"]) < float(rows[0]["first_frequency_hz"]) < f1, rows)

# ---- a CSV sweep over a base request --------------------------------------------------------
sweep = ("# the top section's length and the modes asked for\n"
         "model.sections[0].length, params.modes\n"
         "5 m, 2\n"
         "\n"
         "6.5 m, 7\n"
         "8 m, 4\n")
st, b, _ = srv.json("POST", "/api/v1/batches", {"base": axial(), "sweep_csv": sweep})
check("a CSV sweep over a base request is 201 with one case per row", st == 201 and b["total"] == 3, (st, b))
check("the sweep's columns are the header's paths", b.get("columns") == ["model.sections[0].length", "params.modes"], b)
check("each case shows its inputs", b["jobs"][2]["inputs"] == {"model.sections[0].length": "8 m", "params.modes": "4"},
      b["jobs"][2])
check("the row equal to an earlier case is that job (cache key reused, not recomputed)",
      b["jobs"][1]["id"] == fin["jobs"][0]["id"] and b["jobs"][1]["cached"] is True, (b["jobs"][1], fin["jobs"][0]))
sb = wait_batch(b["id"])
check("the sweep ends succeeded", sb["status"] == "succeeded", sb)
st, j, _ = srv.submit(axial(length_m="8 m", modes=4))
check("a single request equal to a sweep row finds the sweep's job (the path was applied exactly)",
      st == 200 and j["id"] == sb["jobs"][2]["id"] and j["cached"] is True, (st, j))
st, hd, body = srv.request("GET", "/api/v1/batches/%s?format=csv" % b["id"])
head, rows = csv_rows(body)
check("the sweep summary carries the varied inputs",
      head[5:7] == ["model.sections[0].length", "params.modes"] and rows[2]["model.sections[0].length"] == "8 m", (head, rows))
check("modes_found is each row's params.modes", [r["modes_found"] for r in rows] == ["2", "7", "4"], rows)

# ---- errors, each with its status, code and path ------------------------------------------
bad_len = axial()
bad_len["model"]["sections"][0]["length"] = "-5 m"
cases = [
    ("malformed JSON", b"{\"jobs\": [", 400, "invalid_json", None),
    ("an array body", [axial()], 422, "invalid_value", None),
    ("an unknown field", {"jobs": [axial()], "colour": 1}, 422, "unknown_field", "colour"),
    ("neither jobs nor a sweep", {"label": "x"}, 422, "missing_field", "jobs"),
    ("jobs and a sweep at once", {"jobs": [axial()], "base": axial(), "sweep_csv": "params.modes\n3\n"}, 422,
     "invalid_value", None),
    ("an empty jobs array", {"jobs": []}, 422, "invalid_value", "jobs"),
    ("an invalid case", {"jobs": [axial(), bad_len]}, 422, "invalid_value", "jobs[1].model.sections[0].length"),
    ("an unknown kind in a case", {"jobs": [dict(axial(), kind="modal.sideways")]}, 422, "unknown_kind", None),
    ("a sweep without base", {"sweep_csv": "params.modes\n3\n"}, 422, "missing_field", "base"),
    ("a sweep that is not a string", {"base": axial(), "sweep_csv": 5}, 422, "invalid_value", "sweep_csv"),
    ("a sweep with a header only", {"base": axial(), "sweep_csv": "params.modes\n"}, 422, "invalid_value", "sweep_csv"),
    ("a sweep column outside model/params", {"base": axial(), "sweep_csv": "kind\nmodal.axial\n"}, 422,
     "invalid_value", "sweep_csv"),
    ("a malformed sweep path", {"base": axial(), "sweep_csv": "params..modes\n3\n"}, 422, "invalid_value", "sweep_csv"),
    ("a sweep row with too few cells", {"base": axial(), "sweep_csv": "params.modes,params.max_frequency\n3\n"}, 422,
     "invalid_value", "sweep_csv"),
    ("an empty sweep cell", {"base": axial(), "sweep_csv": "params.modes,params.max_frequency\n3,\n"}, 422,
     "invalid_value", "sweep_csv"),
    ("a sweep index past the end", {"base": axial(), "sweep_csv": "model.sections[9].length\n5 m\n"}, 422,
     "invalid_value", "sweep_csv"),
    ("an invalid sweep value", {"base": axial(), "sweep_csv": "model.sections[0].length\n5 m\n-3 m\n"}, 422,
     "invalid_value", "sweep_csv"),
    ("a sweep value of the wrong dimension", {"base": axial(), "sweep_csv": "model.sections[0].length\n5 kg\n"}, 422,
     None, "sweep_csv"),
    ("a label that is not a string", {"jobs": [axial()], "label": 3}, 422, "invalid_value", "label"),
    ("10 001 cases", {"base": axial(), "sweep_csv": "params.modes\n" + "3\n" * 10001}, 422, "limit_exceeded",
     "sweep_csv"),
]
for what, body, status, code, path in cases:
    st, got, _ = srv.json("POST", "/api/v1/batches", body)
    check("a batch with %s is %d %s" % (what, status, code or ""), st == status and is_error(got, code, path), (st, got))
st, hd, body = srv.request("POST", "/api/v1/batches", b"jobs=1", {"Content-Type": "application/x-www-form-urlencoded"})
check("a batch as a form is 415", st == 415, st)
line, _ = srv.raw_head_only("POST", "/api/v1/batches", {"Content-Type": "application/json",
                                                        "Content-Length": str(33 << 20)})
check("a batch body declared over the 32 MiB batch limit is 413 at once", " 413 " in line, line)
line, _ = srv.raw_head_only("POST", "/api/v1/jobs", {"Content-Type": "application/json",
                                                     "Content-Length": str(2 << 20)})
check("the single-job limit stays 1 MiB (the batch limit is separate)", " 413 " in line, line)
st, got, _ = srv.json("GET", "/api/v1/batches/bdoesnotexist000")
check("an unknown batch is 404", st == 404 and is_error(got, "not_found"), (st, got))
st, got, _ = srv.json("GET", "/api/v1/batches/%s?format=xml" % bid)
check("?format=xml is 400", st == 400 and is_error(got, "bad_request", "format"), (st, got))
st, got, hd = srv.json("PUT", "/api/v1/batches")
check("PUT /api/v1/batches is 405 with Allow", st == 405 and hd.get("allow") == "GET, HEAD, POST", (st, hd))

# ---- 10 000 cases in one request; single jobs and a later batch are not starved -----------
rows = "\n".join("%.4f m" % (5.1 + i * 1e-4) for i in range(10000))
t = time.time()
st, big, _ = srv.json("POST", "/api/v1/batches", {"base": axial(), "sweep_csv": "model.sections[0].length\n" + rows},
                      timeout=120)
secs = time.time() - t
check("a 10 000-case sweep is accepted in one request (201)", st == 201 and big["total"] == 10000, (st, big and big.get("total")))
print("# 10 000 cases accepted in %.1f s" % secs)
check("its jobs are queued although queue_max = 5 (batches have their own limit)",
      big["counts"]["queued"] + big["counts"]["running"] + big["counts"]["succeeded"] == 10000, big["counts"])
t = time.time()
st, j, _ = srv.submit(axial(length_m="9.5 m"), wait=30)
check("a single job submitted behind 10 000 batch jobs is 201 and ends within its wait",
      st == 201 and j["status"] == "succeeded", (st, j))
print("# the single job took %.1f s" % (time.time() - t))
st, small, _ = srv.json("POST", "/api/v1/batches",
                        {"base": axial(), "sweep_csv": "model.sections[1].length\n5.5 m\n6.5 m\n"})
check("a second, small batch is accepted", st == 201 and small["total"] == 2, (st, small))
fs = wait_batch(small["id"], timeout=30)
check("the small batch finishes while the big one waits (round-robin between batches)",
      fs and fs["status"] == "succeeded", fs)
st, got, _ = srv.json("POST", "/api/v1/batches",
                      {"base": axial(), "sweep_csv": "model.sections[2].length\n" + "\n".join("%d m" % (201 + i) for i in range(500))})
check("past batch_queue_max queued batch jobs a new batch is 503 queue_full", st == 503 and is_error(got, "queue_full"),
      (st, got))
st, j, _ = srv.submit(axial(length_m="9.75 m"))
check("single jobs are still accepted then (201)", st == 201, (st, j))
st, c, _ = srv.json("DELETE", "/api/v1/batches/" + big["id"], timeout=60)
check("DELETE cancels the big batch's queued jobs", st == 200 and c["counts"]["queued"] == 0
      and c["counts"]["cancelled"] > 9000, (st, c and c["counts"]))
check("a batch with cancelled jobs reports cancelled once the running ones end",
      wait_batch(big["id"], 20)["status"] in ("cancelled", "failed"), "")
st, hd, body = srv.request("GET", "/api/v1/batches/%s?format=csv" % big["id"], timeout=60)
check("the big batch's summary has 10 000 rows", st == 200 and body.count(b"\n") == 10001, (st, body.count(b"\n")))
rc = srv.stop()
check("the server stops cleanly with batch jobs cancelled", rc == 0, rc)
done()
