"""tests/http/test_deploy.py: the multi-node deployment of deploy/ (issue 15) as far as this
machine can run it. Container images cannot be pulled here (no registry), so the files are
checked for what would break them, and the topology they describe is run natively:
- deploy/compose.yaml parses and wires PostgreSQL, two nodes on --store and nginx with
  deploy/nginx-nodes.conf; deploy/Containerfile's entrypoint flags are the binary's, and its
  runtime stage installs the Debian package of every library the binaries link directly;
- a throw-away PostgreSQL cluster, two drilldyn nodes on it and nginx run with the repo's
  nginx-nodes.conf (only addresses and temp paths rewritten): requests through nginx reach
  both nodes, a job submitted through nginx is waited on and read through it, and with one
  node stopped every request (a submission too) is still answered by the other.
nginx comes from mk/nginx.sh (Debian's package unpacked into build/, never installed).
Python 3 standard library plus PyYAML (python3-yaml)."""
import http.client
import json
import os
import re
import signal
import socket
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import pg_cluster  # noqa: E402
from drilldyn_http import BIN, SLOW, Server, axial, check, done  # noqa: E402

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
DEPLOY = os.path.join(ROOT, "deploy")


# ---- the files ---------------------------------------------------------------------------------
def check_compose():
    try:
        import yaml
    except ImportError:
        check("PyYAML is installed to read deploy/compose.yaml (python3-yaml, mk/deps.sh)", False)
        return
    with open(os.path.join(DEPLOY, "compose.yaml")) as f:
        comp = yaml.safe_load(f)
    svc = comp.get("services", {})
    check("compose.yaml has PostgreSQL, two nodes and nginx",
          set(svc) >= {"db", "node1", "node2", "nginx"}, sorted(svc))
    db_env = svc.get("db", {}).get("environment", {})
    for name in ("node1", "node2"):
        node = svc.get(name, {})
        cmd = node.get("command", [])
        url = cmd[cmd.index("--store") + 1] if "--store" in cmd else ""
        m = re.match(r"postgresql://([^:@/]+)(?::[^@]*)?@db/(\w+)$", url)
        check("%s runs on the shared store of service db as its user and database (%s)" % (name, url),
              m and m.group(1) == db_env.get("POSTGRES_USER") and m.group(2) == db_env.get("POSTGRES_DB"),
              cmd)
        check("%s waits for the database to be healthy" % name,
              node.get("depends_on", {}).get("db", {}).get("condition") == "service_healthy",
              node.get("depends_on"))
    scratch = [v for n in ("node1", "node2") for v in svc.get(n, {}).get("volumes", [])]
    check("each node has its own scratch volume", len(set(scratch)) == 2, scratch)
    mounts = svc.get("nginx", {}).get("volumes", [])
    conf = [m.split(":")[0] for m in mounts if m.endswith("/etc/nginx/conf.d/default.conf:ro")]
    check("nginx mounts deploy/nginx-nodes.conf", conf and os.path.isfile(os.path.join(DEPLOY, conf[0])),
          mounts)
    up = open(os.path.join(DEPLOY, "nginx-nodes.conf")).read()
    check("nginx-nodes.conf's upstream names both node services",
          re.search(r"server node1:8080", up) and re.search(r"server node2:8080", up))


def needed_packages(binary):
    """The Debian packages of the libraries binary links directly (readelf NEEDED)."""
    out = subprocess.run(["readelf", "-d", binary], stdout=subprocess.PIPE, check=True).stdout.decode()
    libs = re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", out)
    ldd = subprocess.run(["ldd", binary], stdout=subprocess.PIPE).stdout.decode()
    where = dict(re.findall(r"^\s*(\S+) => (\S+)", ldd, re.M))
    pkgs = {}
    for lib in libs:
        path = os.path.realpath(where.get(lib, lib))
        r = subprocess.run(["dpkg", "-S", path], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        if r.returncode != 0:  # a merged-/usr path: dpkg knows the /lib spelling
            r = subprocess.run(["dpkg", "-S", path.replace("/usr/lib/", "/lib/", 1)],
                               stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        pkgs[lib] = r.stdout.decode().split(":")[0] if r.returncode == 0 else None
    return pkgs


def check_containerfile():
    text = open(os.path.join(DEPLOY, "Containerfile")).read()
    stages = text.split("\nFROM ")
    runtime = stages[-1]
    m = re.search(r"apt-get install[^\\]*\\\s*(.*?)\\\s*&&", runtime, re.S)
    listed = set(re.findall(r"[a-z0-9][a-z0-9.+-]+", m.group(1))) - {"no", "install", "recommends"} if m else set()
    base = {"libc6", "libgcc-s1"}  # in debian:12-slim already
    for binary in (BIN, os.path.join(os.path.dirname(BIN), "drilldyn-submit")):
        if not os.path.exists(binary):
            continue
        pkgs = needed_packages(binary)
        missing = sorted("%s (%s)" % (p, lib) for lib, p in pkgs.items() if p not in listed | base)
        check("the Containerfile's runtime stage installs every library %s links (%d)" %
              (os.path.basename(binary), len(pkgs)), not missing, missing)
    ep = re.search(r"ENTRYPOINT \[(.*?)\]", text, re.S)
    flags = re.findall(r'"(--[a-z-]+)"', ep.group(1)) if ep else []
    helptext = subprocess.run([BIN, "--help"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT).stdout.decode()
    check("the Containerfile's entrypoint flags are the binary's (%s)" % " ".join(flags),
          flags and all(f in helptext for f in flags), flags)


# ---- the topology, run natively ------------------------------------------------------------------
def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def nginx_binary():
    r = subprocess.run(["sh", os.path.join(ROOT, "mk", "nginx.sh"), os.path.dirname(BIN) or "build"],
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT)
    path = r.stdout.decode().strip()
    return path if r.returncode == 0 and os.access(path, os.X_OK) else None, r.stderr.decode().strip()


def start_nginx(nginx, tmp, ports):
    """nginx with deploy/nginx-nodes.conf: the upstream servers become the nodes' loopback
    ports, `listen 80` a free loopback port; everything else is the file as shipped."""
    conf = open(os.path.join(DEPLOY, "nginx-nodes.conf")).read()
    conf = conf.replace("server node1:8080", "server 127.0.0.1:%d" % ports[0])
    conf = conf.replace("server node2:8080", "server 127.0.0.1:%d" % ports[1])
    port = free_port()
    conf = conf.replace("listen 80;", "listen 127.0.0.1:%d;" % port)
    temps = "".join("    %s_temp_path %s/%s;\n" % (k, tmp, k) for k in
                    ("client_body", "proxy", "fastcgi", "uwsgi", "scgi"))
    main = ("worker_processes 1;\npid %s/nginx.pid;\nerror_log %s/error.log;\n"
            "events { worker_connections 256; }\nhttp {\n    access_log %s/access.log;\n%s%s\n}\n"
            % (tmp, tmp, tmp, temps, conf))
    if os.geteuid() == 0:
        main = "user root;\n" + main
    path = os.path.join(tmp, "nginx.conf")
    with open(path, "w") as f:
        f.write(main)
    proc = subprocess.Popen([nginx, "-p", tmp, "-c", path, "-e", os.path.join(tmp, "error.log"),
                             "-g", "daemon off;"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    end = time.time() + 10 * SLOW
    while time.time() < end and proc.poll() is None:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=1).close()
            return proc, port
        except OSError:
            time.sleep(0.05)
    err = proc.stderr.read().decode() if proc.poll() is not None else ""
    raise RuntimeError("nginx did not start: " + err + open(os.path.join(tmp, "error.log")).read()[-500:])


def call(port, method, path, body=None):
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=70 * SLOW)
    data = json.dumps(body).encode() if body is not None else None
    c.request(method, path, body=data, headers={"Content-Type": "application/json"} if data else {})
    r = c.getresponse()
    raw = r.read()
    c.close()
    try:
        return r.status, json.loads(raw or b"null")
    except ValueError:
        return r.status, raw


def check_topology(pg, nginx):
    tmp = tempfile.mkdtemp(prefix="drilldyn-deploy-")
    os.chmod(tmp, 0o755)
    nodes = [Server(workers=1, extra=["--store", pg.url]).start() for _ in range(2)]
    proc, port = start_nginx(nginx, tmp, [n.port for n in nodes])
    try:
        st, h = call(port, "GET", "/api/v1/health")
        check("nginx with deploy/nginx-nodes.conf answers for the nodes (200)", st == 200, (st, h))
        statuses = [call(port, "GET", "/api/v1/jobs")[0] for _ in range(12)]
        served = [n.log_text().count('path="/api/v1/jobs" status=200') for n in nodes]
        check("requests through nginx reach both nodes (%s)" % served,
              all(s == 200 for s in statuses) and all(x > 0 for x in served), (statuses, served))
        st, j = call(port, "POST", "/api/v1/jobs?wait=%d" % min(60, int(30 * SLOW)), axial(length_m="7.777 m"))
        check("a job submitted through nginx is waited on and succeeds (201)",
              st == 201 and j and j.get("status") == "succeeded", (st, j))
        st, r = call(port, "GET", "/api/v1/jobs/%s/result" % (j or {}).get("id", "x"))
        check("and its result is read through nginx", st == 200 and isinstance(r, dict) and r.get("modes"),
              st)
        nodes[0].stop()
        got = [call(port, "GET", "/api/v1/jobs")[0] for _ in range(6)]
        st, j2 = call(port, "POST", "/api/v1/jobs?wait=%d" % min(60, int(30 * SLOW)), axial(length_m="7.778 m"))
        got += [call(port, "POST", "/api/v1/jobs", axial(length_m="7.7%d m" % (80 + i)))[0] for i in range(3)]
        check("with one node stopped every request through nginx is answered by the other (%s, %s)"
              % (got, st), all(s in (200, 201) for s in got) and st == 201 and j2 and
              j2.get("status") == "succeeded", (got, st, j2))
    finally:
        proc.send_signal(signal.SIGQUIT)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
        for n in nodes:
            n.stop()


check_compose()
check_containerfile()
nginx, why = nginx_binary()
if not pg_cluster.find_bin():
    print("# " + pg_cluster.skip_message())
elif not nginx:
    print("# SKIP: no nginx (%s): the two-node topology behind nginx did NOT run" % why)
else:
    with pg_cluster.PgCluster() as pg:
        check_topology(pg, nginx)
done()
