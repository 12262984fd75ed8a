"""tests/http/test_tenancy.py: tenancy and per-key budgets against the live server (issue 19).
Two submit keys A and B, a read key R and an admin key: with auth on a key sees, lists,
cancels and uses only its own jobs, results, batches (and their CSV summaries) and uploads;
another key's id answers exactly as a missing one; a job both keys asked for is visible to
both and cancelled only when the last owner cancels; admin sees everything; jobs from an
auth-off past have no owner (admin only). Budgets: key_cost_budget and key_batch_cases_max
(config and per key) refuse with 429 budget_exceeded naming the budget, with Retry-After."""
import os
import re
import subprocess
import sys
import tempfile

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import BIN, Server, axial, heavy, check, done, is_error  # noqa: E402

tmp = tempfile.TemporaryDirectory(prefix="drilldyn-tenancy-")
data = tmp.name + "/data"
os.makedirs(data)

# ---- a job of an auth-off past: no owner ---------------------------------------------------
old = Server(data_dir=data, workers=1, config="auth = off\n").start()
st, past, _ = old.submit(axial(7.5), wait=30)
check("auth off: a job is submitted without a key", st == 201 and past["status"] == "succeeded", (st, past))
old.stop()


def keys(*args):
    return subprocess.run([BIN, "keys"] + list(args) + ["--data", data], capture_output=True, timeout=20)


ka = keys("create", "--role", "submit", "--label", "A").stdout.decode().strip()
kb = keys("create", "--role", "submit", "--label", "B").stdout.decode().strip()
kr = keys("create", "--role", "read", "--label", "R").stdout.decode().strip()
kadm = keys("create", "--role", "admin").stdout.decode().strip()
check("four keys", all(k.startswith("ddk_k") for k in (ka, kb, kr, kadm)), (ka, kb, kr, kadm))
srv = Server(data_dir=data, workers=1, config="auth = on\nkey_cost_budget = 100000\n").start()


def req(method, path, key, body=None, headers=None):
    h = dict(headers or {})
    h["Authorization"] = "Bearer " + key
    return srv.json(method, path, body, h)


def raw(method, path, key):
    return srv.request(method, path, None, {"Authorization": "Bearer " + key})


def missing_like(st, b, what):
    """The answer of a missing job or batch: 404 not_found."""
    return st == 404 and is_error(b, "not_found") and what in b["error"]["message"]


NOJOB = "j" + "0" * 24
NOBATCH = "b" + "0" * 24
st_no, b_no, _ = req("GET", "/api/v1/jobs/" + NOJOB, ka)
check("a job id that does not exist is 404 not_found", missing_like(st_no, b_no, "job"), (st_no, b_no))

# ---- the past job: admin only ---------------------------------------------------------------
st, b, _ = req("GET", "/api/v1/jobs/" + past["id"], ka)
check("a job made with auth off has no owner: key A gets 404", st == 404 and b == b_no, (st, b))
st, b, _ = req("GET", "/api/v1/jobs/" + past["id"], kadm)
check("admin sees it", st == 200 and b["id"] == past["id"], (st, b))

# ---- jobs and results -----------------------------------------------------------------------
st, ja, _ = req("POST", "/api/v1/jobs?wait=30", ka, axial(11.0))
check("A submits a job (201, succeeded)", st == 201 and ja["status"] == "succeeded", (st, ja))
jid = ja["id"]
for who, key in (("A", ka), ("admin", kadm)):
    st, b, _ = req("GET", "/api/v1/jobs/" + jid, key)
    check("%s reads A's job (200)" % who, st == 200 and b["id"] == jid, (st, b))
    st, b, _ = req("GET", "/api/v1/jobs/%s/result" % jid, key)
    check("%s reads A's result (200)" % who, st == 200 and "modes" in b, (st, b))
for who, key in (("B", kb), ("R", kr)):
    st, b, _ = req("GET", "/api/v1/jobs/" + jid, key)
    check("%s gets A's job as a missing one (same 404 body)" % who,
          st == 404 and b == b_no, (st, b))
    st, b, _ = req("GET", "/api/v1/jobs/%s/result" % jid, key)
    check("%s gets A's result as missing (404)" % who, missing_like(st, b, "job"), (st, b))
    st, _, body = raw("GET", "/api/v1/jobs/%s/result?format=csv" % jid, key)
    check("%s gets A's CSV result as missing (404)" % who, st == 404, (st, body[:200]))
    st, b, _ = req("GET", "/api/v1/jobs/%s?wait=1" % jid, key)
    check("%s cannot wait on A's job either (404)" % who, st == 404, (st, b))
st, b, _ = req("DELETE", "/api/v1/jobs/" + jid, kb)
check("B's cancel of A's finished job is 404, not 409 (no existence leak)",
      st == 404 and b == b_no, (st, b))


def listed(key):
    st, b, _ = req("GET", "/api/v1/jobs?limit=500", key)
    return st, [j["id"] for j in (b or {}).get("jobs", [])]


st, ids = listed(ka)
check("A's list holds its job and not the ownerless past one", st == 200 and jid in ids and past["id"] not in ids,
      (st, ids))
st, ids = listed(kb)
check("B's list is empty", st == 200 and ids == [], (st, ids))
st, ids = listed(kadm)
check("admin's list holds every job", st == 200 and jid in ids and past["id"] in ids, (st, ids))

# ---- a job both keys asked for: visible to both, cancelled by the last ---------------------
st, blocker, _ = req("POST", "/api/v1/jobs", ka, heavy(1))
st2, hj, _ = req("POST", "/api/v1/jobs", ka, heavy(2))
check("A queues two heavy jobs (the second waits behind the first)", st == 201 and st2 == 201, (st, st2, hj))
hid = hj["id"]
st, b, _ = req("DELETE", "/api/v1/jobs/" + hid, kb)
check("B cannot cancel A's queued job: 404", st == 404 and b == b_no, (st, b))
st, b, _ = req("POST", "/api/v1/jobs", kb, heavy(2))
check("B asks for the same heavy job: 200, the same job, cached", st == 200 and b["id"] == hid and b["cached"],
      (st, b))
st, b, _ = req("GET", "/api/v1/jobs/" + hid, kb)
check("B now sees the shared job", st == 200 and b["id"] == hid, (st, b))
st, ids = listed(kb)
check("and lists it", hid in ids and jid not in ids, ids)
st, b, _ = req("DELETE", "/api/v1/jobs/" + hid, ka)
check("A's cancel of the shared job withdraws A only: 200 withdrawn, still not cancelled",
      st == 200 and b.get("withdrawn") is True and b.get("status") in ("queued", "running"), (st, b))
st, b, _ = req("GET", "/api/v1/jobs/" + hid, kadm)
check("the job waits on for B", st == 200 and b["status"] in ("queued", "running"), (st, b))
st, b, _ = req("GET", "/api/v1/jobs/" + hid, ka)
check("A, no longer an owner, gets 404", st == 404, (st, b))
st, b, _ = req("DELETE", "/api/v1/jobs/" + hid, kb)
check("B, the last owner, cancels it: 200 cancelled", st == 200 and b["status"] == "cancelled", (st, b))
st, b, _ = req("DELETE", "/api/v1/jobs/" + blocker["id"], kadm)
check("admin cancels any key's job", st == 200 and b["status"] == "cancelled", (st, b))

# ---- batches and their CSV summaries --------------------------------------------------------
st, ba, _ = req("POST", "/api/v1/batches", ka, {"jobs": [axial(12.0), axial(12.5)]})
check("A submits a batch (201)", st == 201 and ba and ba.get("id"), (st, ba))
bid = ba["id"]
st_nb, b_nb, _ = req("GET", "/api/v1/batches/" + NOBATCH, kb)
for who, key in (("B", kb), ("R", kr)):
    st, b, _ = req("GET", "/api/v1/batches/" + bid, key)
    check("%s gets A's batch as a missing one (404, same message shape)" % who,
          st == 404 and st_nb == 404 and b["error"]["message"] == b_nb["error"]["message"].replace(NOBATCH, bid),
          (st, b, b_nb))
    st, _, body = raw("GET", "/api/v1/batches/%s?format=csv" % bid, key)
    check("%s gets A's batch CSV summary as missing (404)" % who, st == 404, (st, body[:200]))
st, b, _ = req("DELETE", "/api/v1/batches/" + bid, kb)
check("B cannot cancel A's batch: 404", st == 404 and is_error(b, "not_found"), (st, b))
for who, key in (("A", ka), ("admin", kadm)):
    st, b, _ = req("GET", "/api/v1/batches/" + bid, key)
    check("%s reads A's batch" % who, st == 200 and b["id"] == bid, (st, b))
    st, hd, body = raw("GET", "/api/v1/batches/%s?format=csv" % bid, key)
    check("%s reads its CSV summary" % who, st == 200 and hd.get("content-type", "").startswith("text/csv"),
          (st, body[:200]))
# the batch list (GET /api/v1/batches): a key's own, admin's every one
st, bb, _ = req("POST", "/api/v1/batches", kb, {"jobs": [axial(12.75)]})
check("B submits a batch of its own (201)", st == 201 and bb and bb.get("id"), (st, bb))
lists = {who: req("GET", "/api/v1/batches", key) for who, key in (("A", ka), ("B", kb), ("admin", kadm))}
ids_of = {who: [x["id"] for x in (l[1] or {}).get("batches", [])] for who, l in lists.items()}
check("A's batch list holds A's batch only (%s)" % ids_of["A"],
      lists["A"][0] == 200 and bid in ids_of["A"] and bb["id"] not in ids_of["A"], lists["A"][:2])
check("B's batch list holds B's batch only", lists["B"][0] == 200 and ids_of["B"] == [bb["id"]], lists["B"][:2])
check("admin's batch list holds both, newest first",
      lists["admin"][0] == 200 and ids_of["admin"][:2] == [bb["id"], bid], ids_of["admin"])
first = (lists["A"][1] or {}).get("batches", [{}])[0]
check("a listed batch carries its size, progress and link",
      first.get("total") == 2 and 0 <= first.get("progress", -1) <= 1 and
      first.get("links", {}).get("self") == "/api/v1/batches/" + bid, first)
st, b, _ = req("GET", "/api/v1/batches?limit=1", kadm)
st2, b2, _ = req("GET", "/api/v1/batches?limit=1&before=" + (b or {}).get("next", ""), kadm) if b and b.get("next") else (0, None, None)
check("the batch list pages with limit and before",
      st == 200 and len(b["batches"]) == 1 and b["next"] == bb["id"] and st2 == 200 and
      b2["batches"][0]["id"] == bid, (b, b2))
st, b, _ = req("GET", "/api/v1/batches?limit=0", ka)
check("a bad limit is 400 naming it", st == 400 and is_error(b, None, "limit"), (st, b))
st, ids = listed(ka)
case_ids = [it["id"] for it in ba.get("jobs", [])]
check("A owns its batch's case jobs (listed)", case_ids and all(c in ids for c in case_ids), (case_ids, ids))
st, b, _ = req("DELETE", "/api/v1/batches/" + bid, ka)
check("A cancels its own batch (200)", st == 200, (st, b))

# ---- uploads --------------------------------------------------------------------------------
CSV = "time,hookload,disp\n" + "".join("%.3f,%d,%d\n" % (i * 0.001, 1000 + i, i) for i in range(200))
st, up, _ = srv.json("POST", "/api/v1/uploads", CSV, {"Content-Type": "text/csv", "Authorization": "Bearer " + ka})
check("A uploads a log (201)", st == 201 and up and len(up.get("id", "")) == 64, (st, up))
model = axial()["model"]
model["components"] = [{"type": "sensor", "name": "surface", "at": "10 m"}]


def surface(upload_id):
    return {"kind": "identify.surface", "model": model,
            "params": {"upload": upload_id, "sensor": "surface", "field": "axial",
                       "channels": {"time": "time", "force": "hookload", "displacement": "disp"}}}


NOUP = "f" * 64
st_nu, b_nu, _ = req("POST", "/api/v1/jobs", kb, surface(NOUP))
check("a job naming no upload is 422 at params.upload", st_nu == 422 and is_error(b_nu, "invalid_value", "params.upload"),
      (st_nu, b_nu))
st, b, _ = req("POST", "/api/v1/jobs", kb, surface(up["id"]))
check("B's job naming A's upload is refused exactly as a missing upload",
      st == 422 and b["error"]["code"] == b_nu["error"]["code"] and b["error"].get("path") == "params.upload" and
      b["error"]["message"] == b_nu["error"]["message"].replace(NOUP, up["id"]), (st, b, b_nu))
st, b, _ = req("POST", "/api/v1/batches", kb, {"jobs": [surface(up["id"])]})
check("and so is B's batch naming it", st == 422 and "params.upload" in b["error"].get("path", "") and
      "no uploaded log" in b["error"]["message"], (st, b))
st, ja_up, _ = req("POST", "/api/v1/jobs", ka, surface(up["id"]))
check("A's job on A's upload is accepted (201)", st == 201, (st, ja_up))
st, b, _ = req("POST", "/api/v1/jobs", kadm, surface(up["id"]))
check("admin may use any upload (the same request: 200, cached)", st == 200 and b["id"] == ja_up["id"], (st, b))
st, up_b, _ = srv.json("POST", "/api/v1/uploads", CSV, {"Content-Type": "text/csv", "Authorization": "Bearer " + kb})
check("B uploading the same bytes gets the same id (200) and owns it too", st == 200 and up_b["id"] == up["id"],
      (st, up_b))
st, b, _ = req("POST", "/api/v1/jobs", kb, surface(up["id"]))
check("then B's job on it is accepted (the same job as A's: 200)", st == 200 and b["id"] == ja_up["id"], (st, b))

# ---- budgets --------------------------------------------------------------------------------
st, kc, _ = req("POST", "/api/v1/keys", kadm, {"role": "submit", "batch_cases_max": 3, "cost_budget": 0})
check("admin creates a key with its own batch_cases_max", st == 201 and kc.get("key"), (st, kc))
st, kl, _ = req("GET", "/api/v1/keys", kadm)
mine = [k for k in (kl or {}).get("keys", []) if k["id"] == kc.get("id")]
check("the key list shows its budgets", st == 200 and mine and mine[0]["batch_cases_max"] == 3 and
      mine[0]["cost_budget"] == 0, (st, mine))
st, b, hd = req("POST", "/api/v1/batches", kc["key"], {"jobs": [axial(13.0 + i * 0.1) for i in range(4)]})
e = (b or {}).get("error", {})
check("a batch past the key's batch_cases_max is 429 budget_exceeded naming it, with Retry-After",
      st == 429 and e.get("code") == "budget_exceeded" and e.get("budget") == "key_batch_cases_max" and
      e.get("limit") == 3 and e.get("asked") == 4 and int(hd.get("retry-after", "0")) > 0, (st, b, hd))
st, b, _ = req("POST", "/api/v1/batches", kc["key"], {"jobs": [axial(13.0 + i * 0.1) for i in range(3)]})
check("a batch within it is accepted", st == 201, (st, b))
st, b, _ = req("POST", "/api/v1/keys", kadm, {"role": "submit", "cost_budget": -1})
check("a negative cost_budget is 422 naming it", st == 422 and is_error(b, "invalid_value", "cost_budget"), (st, b))

# the cost of a job is the server's estimate (logged as cost=); a budget just above one
# heavy job takes one and refuses the second while the first is queued or running
est = [float(x) for x in re.findall(r"job id=%s kind=\S+ status=queued cost=([0-9.e+-]+)" % hid, srv.log_text())]
check("the server logs each job's estimated cost", est, srv.log_text()[-2000:])
heavy_cost = est[0] if est else 1.0
st, kd, _ = req("POST", "/api/v1/keys", kadm, {"role": "submit", "cost_budget": int(heavy_cost * 1.5) + 1})
budget = int(heavy_cost * 1.5) + 1
st, b1, _ = req("POST", "/api/v1/jobs", kd["key"], heavy(10))
st2, b2, hd = req("POST", "/api/v1/jobs", kd["key"], heavy(11))
e = (b2 or {}).get("error", {})
check("the first heavy job fits key_cost_budget %d s, the second is 429 naming it" % budget,
      st == 201 and st2 == 429 and e.get("code") == "budget_exceeded" and e.get("budget") == "key_cost_budget" and
      e.get("limit") == budget and e.get("used", 0) > 0 and "retry-after" in hd, (st, b1, st2, b2))
req("DELETE", "/api/v1/jobs/" + b1["id"], kd["key"])
st, b3, _ = req("POST", "/api/v1/jobs", kd["key"], heavy(11))
check("once the first is cancelled the budget has room again (201)", st == 201, (st, b3))
req("DELETE", "/api/v1/jobs/" + b3["id"], kd["key"])
srv.stop()

# ---- the configured default budget, and auth off: no budgets, no owners ---------------------
srv = Server(data_dir=data, workers=1, config="auth = on\nkey_batch_cases_max = 2\n").start()
st, b, _ = req("POST", "/api/v1/batches", ka, {"jobs": [axial(14.0 + i * 0.1) for i in range(3)]})
check("key_batch_cases_max from the config file applies to every key",
      st == 429 and b["error"].get("budget") == "key_batch_cases_max" and b["error"].get("limit") == 2, (st, b))
srv.stop()
srv = Server(data_dir=data, workers=1, config="auth = off\nkey_batch_cases_max = 2\n").start()
st, b, _ = srv.json("POST", "/api/v1/batches", {"jobs": [axial(14.0 + i * 0.1) for i in range(3)]})
check("auth off: no per-key budget", st == 201, (st, b))
st, b, _ = srv.json("GET", "/api/v1/jobs/" + jid)
check("auth off: every job is visible, as before", st == 200 and b["id"] == jid, (st, b))
st, b, _ = srv.json("GET", "/api/v1/jobs?limit=500")
check("auth off: the list shows every key's jobs", st == 200 and {jid, past["id"]} <= {j["id"] for j in b["jobs"]},
      (st, b))
srv.stop()
done()
