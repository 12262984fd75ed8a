"""tests/http/test_static.py: the dashboard's files. After `make` the server run from the
repository root serves every file with the vendored uPlot and /api/v1/health says
"static": "ok"; served from a folder that lacks the chart library it says "incomplete",
logs a warning at start, and the page carries the banner that app.js shows then."""
import os
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import BIN, Server, check, done  # noqa: E402

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))

srv = Server(workers=1).start()
st, h, _ = srv.json("GET", "/api/v1/health")
check("after make the dashboard is complete: health says static ok", st == 200 and h.get("static") == "ok", h)
for url in ("/", "/app.js", "/style.css", "/vendor/uPlot.iife.min.js", "/vendor/uPlot.min.css") + tuple(
        "/js/" + f for f in sorted(os.listdir(os.path.join(ROOT, "static", "js"))) if f.endswith(".js")):
    st, hd, body = srv.request("GET", url)
    check("GET %s is served" % url, st == 200 and len(body) > 100, (st, len(body or b"")))
    if url.endswith(".js"):
        check("%s as JavaScript (module scripts need it)" % url,
              hd.get("content-type", "").startswith("text/javascript"), hd.get("content-type"))
srv.stop()
check("a complete dashboard logs no static warning", "static=incomplete" not in srv.log_text(), "")

tmp = tempfile.mkdtemp(prefix="drilldyn-static-")
try:
    part = os.path.join(tmp, "static")
    os.mkdir(part)
    for f in ("index.html", "app.js", "style.css"):
        shutil.copy(os.path.join(ROOT, "static", f), part)
    # what static.c leaves out: hidden files, unknown types, names a URL would have to escape
    os.mkdir(os.path.join(part, "js"))
    for f, text in ((".hidden.js", "x"), ("notes.md", "x"), ("js/a b.js", "x"), ("js/ok.js", "export const ok = 1;\n")):
        open(os.path.join(part, f), "w").write(text)
    srv = Server(workers=1, config="static = %s\n" % part).start()
    st, h, _ = srv.json("GET", "/api/v1/health")
    check("without static/vendor health says static incomplete", st == 200 and h.get("static") == "incomplete", h)
    check("health stays 200 ok otherwise", h.get("status") == "ok", h)
    st, _, body = srv.request("GET", "/")
    check("the page is still served, with its banner for missing charts",
          st == 200 and b'id="static-banner"' in body, st)
    st, _, _ = srv.request("GET", "/vendor/uPlot.iife.min.js")
    check("the missing file is a 404", st == 404, st)
    st, hd, body = srv.request("GET", "/js/ok.js")
    check("a module of the folder's js/ is served as JavaScript",
          st == 200 and body.startswith(b"export") and hd.get("content-type", "").startswith("text/javascript"), st)
    got = [srv.request("GET", u)[0] for u in ("/.hidden.js", "/notes.md", "/js/a%20b.js", "/js/../app.js", "/js")]
    check("hidden files, unknown types, odd names, dot segments and folders are 404", got == [404] * 5, got)
    srv.stop()
    log = srv.log_text()
    check("the server warned at start that the dashboard is incomplete",
          "level=warning static=incomplete" in log and "missing=2" in log, log[-600:])

    # make install into a DESTDIR: the installed binary finds its dashboard, complete,
    # from any working directory (PREFIX/share/drilldyn/static, server/main.c)
    dest = os.path.join(tmp, "dest")
    env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL")}
    build = os.path.relpath(os.path.dirname(os.path.abspath(BIN)), ROOT)
    mk = subprocess.run(["make", "--no-print-directory", "-s", "install", "BUILD=" + build,
                         "PREFIX=/opt/dd", "DESTDIR=" + dest], cwd=ROOT, env=env,
                        capture_output=True, text=True, timeout=600)
    check("make install PREFIX DESTDIR runs", mk.returncode == 0, mk.stderr[-500:])
    inst = dest + "/opt/dd"
    want = ["bin/drilldyn", "bin/drilldyn-submit", "share/drilldyn/static/index.html",
            "share/drilldyn/static/js/main.js", "share/drilldyn/static/js/units.js",
            "share/drilldyn/static/vendor/uPlot.iife.min.js", "share/drilldyn/static/vendor/uPlot.min.css"]
    check("it installs the binaries and the dashboard with uPlot",
          all(os.path.isfile(os.path.join(inst, w)) for w in want),
          [w for w in want if not os.path.isfile(os.path.join(inst, w))])
    unit = os.path.join(dest, "etc/systemd/system/drilldyn.service")
    conf = os.path.join(dest, "etc/drilldyn/drilldyn.conf")
    text = open(unit).read() if os.path.isfile(unit) else ""
    check("the installed unit runs PREFIX/bin/drilldyn", "ExecStart=/opt/dd/bin/drilldyn " in text, text[:0])
    check("the installed config points at PREFIX/share/drilldyn/static",
          os.path.isfile(conf) and "static = /opt/dd/share/drilldyn/static" in open(conf).read(), conf)
    data = os.path.join(tmp, "idata")
    os.mkdir(data)
    p = subprocess.Popen([inst + "/bin/drilldyn", "--listen", "127.0.0.1:0", "--data", data, "--workers", "1"],
                         cwd=data, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    try:
        line = p.stdout.readline().decode()
        port = int(line.strip().rsplit(":", 1)[1]) if line.startswith("listening on") else 0
        import http.client
        import json
        c = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
        c.request("GET", "/api/v1/health")
        h = json.loads(c.getresponse().read())
        check("the installed server, started elsewhere, has a complete dashboard", h.get("static") == "ok", h)
    except (OSError, ValueError) as e:
        check("the installed server answers", False, e)
    finally:
        p.terminate()
        p.wait(30)
finally:
    shutil.rmtree(tmp, ignore_errors=True)
done()
