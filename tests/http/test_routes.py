"""tests/http/test_routes.py: the route table (server/routes.c) against the contract, route by
route on a live server with auth on: the Allow header of 405 and OPTIONS, the role each
method needs (401 without a key, 403 with the role below, through with the role), the body
each takes (415 for the wrong media type, 413 for a declared length one byte over its cap,
the cap named in the message), 404 for paths and ids outside the table, and the caching
headers of API answers and dashboard files. The expectations below are written from DESIGN
5.3 and server/limits.h, not read from the server: a row added to routes.c needs its line
here."""
import os
import subprocess
import sys
import tempfile

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import BIN, Server, check, done, is_error  # noqa: E402

JSON_CAP = 1 << 20    # SRV_MAX_JSON_BODY: a job request or a key
BATCH_CAP = 32 << 20  # SRV_MAX_BATCH_BODY: a batch of up to 10000 cases
UPLOAD_CAP = 5000     # upload_max of this server's configuration
ID = "abc123"         # a well-formed id that names nothing

# path: {method: (role, body kind, cap, what the 415 asks for)}; GET rows answer HEAD too.
ROUTES = {
    "/api/v1/jobs": {"GET": ("read", None, 0, None),
                     "POST": ("submit", "json", JSON_CAP, "the job request")},
    "/api/v1/jobs/" + ID: {"GET": ("read", None, 0, None), "DELETE": ("submit", None, 0, None)},
    "/api/v1/jobs/" + ID + "/result": {"GET": ("read", None, 0, None)},
    "/api/v1/jobs/" + ID + "/request": {"GET": ("read", None, 0, None)},
    "/api/v1/uploads": {"POST": ("submit", "upload", UPLOAD_CAP, None)},
    "/api/v1/batches": {"GET": ("read", None, 0, None),
                        "POST": ("submit", "json", BATCH_CAP, "the batch")},
    "/api/v1/batches/" + ID: {"GET": ("read", None, 0, None), "DELETE": ("submit", None, 0, None)},
    "/api/v1/kinds": {"GET": (None, None, 0, None)},
    "/api/v1/health": {"GET": (None, None, 0, None)},
    "/api/v1/units": {"GET": (None, None, 0, None)},
    "/api/v1/openapi.json": {"GET": (None, None, 0, None)},
    "/metrics": {"GET": ("read", None, 0, None)},
    "/api/v1/keys": {"GET": ("admin", None, 0, None),
                     "POST": ("admin", "json", JSON_CAP, "the request")},
    "/api/v1/keys/" + ID: {"DELETE": ("admin", None, 0, None)},
    "/": {"GET": (None, None, 0, None)},
    "/app.js": {"GET": (None, None, 0, None)},
    "/js/units.js": {"GET": (None, None, 0, None)},
}
ORDER = ["GET", "HEAD", "POST", "DELETE"]
BELOW = {"read": None, "submit": "read", "admin": "submit"}

tmp = tempfile.TemporaryDirectory(prefix="drilldyn-routes-")
data = tmp.name + "/data"
os.makedirs(data)
keys = {}
for role in ("read", "submit", "admin"):
    p = subprocess.run([BIN, "keys", "create", "--role", role, "--data", data], capture_output=True, timeout=20)
    keys[role] = p.stdout.decode().strip()
check("three keys, one per role", all(k.startswith("ddk_") for k in keys.values()), keys)
srv = Server(data_dir=data, workers=1, config="auth = on\nupload_max = %d\n" % UPLOAD_CAP).start()


def auth(role):
    return {"Authorization": "Bearer " + keys[role]} if role else {}


def allow_of(methods):
    """The Allow header the contract gives a path: its methods, GET with HEAD, in ORDER."""
    ms = set(methods) | ({"HEAD"} if "GET" in methods else set())
    return ", ".join(m for m in ORDER if m in ms)


def harmless_body(path, method, kind):
    """A body that reaches the handler and is refused there (4xx), changing nothing."""
    if kind == "json":
        return {}
    if kind == "upload":
        return ""
    return None


for path, methods in ROUTES.items():
    allow = allow_of(methods)
    # ---- methods: 405 and OPTIONS carry the same Allow ---------------------------------
    st, hd, _ = srv.request("OPTIONS", path, headers=auth("admin"))
    check("OPTIONS %s: 204 with Allow: %s" % (path, allow), st == 204 and hd.get("allow") == allow, (st, hd))
    for m in ("GET", "POST", "DELETE", "PUT", "PATCH"):
        if m in methods:
            continue
        st, b, hd = srv.json(m, path, headers=auth("admin"))
        check("%s %s: 405 method_not_allowed with Allow: %s" % (m, path, allow),
              st == 405 and is_error(b, "method_not_allowed") and hd.get("allow") == allow, (st, b, hd))
    # ---- roles ---------------------------------------------------------------------------
    for m, (role, kind, cap, what) in methods.items():
        body = harmless_body(path, m, kind)
        ctype = {"Content-Type": "text/csv"} if kind == "upload" else {}
        for tm in ([m, "HEAD"] if m == "GET" else [m]):
            # a keyless HEAD is asked of the first keyed GET row only (a row's role covers both
            # methods): every request without a key counts toward the per-address cap of 20
            # auth failures a minute (server/limits.h SRV_AUTH_FAIL_MAX), which the table's
            # rows would otherwise exceed
            keyless = not (tm == "HEAD" and role and path != "/api/v1/jobs")
            st, hd, _ = srv.request(tm, path, body=body, headers=ctype if keyless else dict(ctype, **auth(role)))
            if role and keyless:
                check("%s %s without a key: 401" % (tm, path), st == 401, st)
            elif not role:
                check("%s %s needs no key" % (tm, path), st not in (401, 403, 405), st)
            if BELOW.get(role):
                h = dict(ctype, **auth(BELOW[role]))
                st, hd, _ = srv.request(tm, path, body=body, headers=h)
                check("%s %s with a %s key: 403 (needs %s)" % (tm, path, BELOW[role], role), st == 403, st)
            if role:
                st, hd, _ = srv.request(tm, path, body=body, headers=dict(ctype, **auth(role)))
                check("%s %s with a %s key gets through to the handler" % (tm, path, role),
                      st not in (401, 403, 405, 413, 415), st)
            check("%s %s: Cache-Control %s" % (tm, path, "no-store" if path.startswith(("/api", "/metrics")) else "no-cache"),
                  hd.get("cache-control") == ("no-store" if path.startswith(("/api", "/metrics")) else "no-cache"), hd)
        # ---- bodies: media type and the declared size against the cap ----------------------
        if kind is None:
            continue
        wrong = "application/json" if kind == "upload" else "text/plain"
        st, b, _ = srv.json(m, path, body=b"x", headers=dict(auth(role), **{"Content-Type": wrong}))
        check("%s %s with Content-Type %s: 415" % (m, path, wrong),
              st == 415 and is_error(b, "unsupported_media_type") and
              (what is None or ("send %s as application/json" % what) in b["error"]["message"]), (st, b))
        h = dict(auth(role), **{"Content-Type": "text/csv" if kind == "upload" else "application/json",
                                 "Content-Length": str(cap + 1)})
        line, raw = srv.raw_head_only(m, path, h)
        check("%s %s declaring %d bytes (cap + 1): 413 at once, naming the cap" % (m, path, cap + 1),
              " 413 " in line and b"limit of %d bytes" % cap in raw, (line, raw[-300:]))

# ---- outside the table: 404 without Allow, before the method is looked at ---------------
for path in ("/api/v1/nothing", "/api/v1/jobs/", "/api/v1/jobs/ABC", "/api/v1/jobs/" + ID + "/other",
             "/api/v1/batches/" + ID + "/x", "/api/v1/keys/", "/api/v1/jobs/" + "a" * 40, "/index.htm",
             "/" + "a" * 300):
    for m in ("GET", "PUT"):
        st, b, hd = srv.json(m, path, headers=auth("admin"))
        check("%s %s: 404 not_found without Allow" % (m, path[:60]),
              st == 404 and is_error(b, "not_found") and "allow" not in hd, (st, b, hd))
done()
