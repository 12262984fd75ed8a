"""tests/http/test_static.py: the dashboard's files. After `make` the server run from the
repository root serves every file with the vendored uPlot and /api/v1/health says
"static": "ok"; served from a folder that lacks the chart library it says "incomplete",
logs a warning at start, and the page carries the banner that app.js shows then."""
import os
import shutil
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import Server, check, done  # noqa: E402

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))

srv = Server(workers=1).start()
st, h, _ = srv.json("GET", "/api/v1/health")
check("after make the dashboard is complete: health says static ok", st == 200 and h.get("static") == "ok", h)
for url in ("/", "/app.js", "/style.css", "/vendor/uPlot.iife.min.js", "/vendor/uPlot.min.css"):
    st, _, body = srv.request("GET", url)
    check("GET %s is served" % url, st == 200 and len(body) > 100, (st, len(body or b"")))
srv.stop()
check("a complete dashboard logs no static warning", "static=incomplete" not in srv.log_text(), "")

tmp = tempfile.mkdtemp(prefix="drilldyn-static-")
try:
    part = os.path.join(tmp, "static")
    os.mkdir(part)
    for f in ("index.html", "app.js", "style.css"):
        shutil.copy(os.path.join(ROOT, "static", f), part)
    srv = Server(workers=1, config="static = %s\n" % part).start()
    st, h, _ = srv.json("GET", "/api/v1/health")
    check("without static/vendor health says static incomplete", st == 200 and h.get("static") == "incomplete", h)
    check("health stays 200 ok otherwise", h.get("status") == "ok", h)
    st, _, body = srv.request("GET", "/")
    check("the page is still served, with its banner for missing charts",
          st == 200 and b'id="static-banner"' in body, st)
    st, _, _ = srv.request("GET", "/vendor/uPlot.iife.min.js")
    check("the missing file is a 404", st == 404, st)
    srv.stop()
    log = srv.log_text()
    check("the server warned at start that the dashboard is incomplete",
          "level=warning static=incomplete" in log and "missing=2" in log, log[-600:])
finally:
    shutil.rmtree(tmp, ignore_errors=True)
done()
