"""tests/pg_cluster.py: a throw-away PostgreSQL cluster for the tests (standard library
only): initdb + postgres from Debian's postgresql package, on a Unix socket in a temporary
folder (listen_addresses = '', no TCP, no system service). initdb refuses to run as root,
so under root the cluster runs as the unprivileged user nobody (the folder chowned to it).

    with PgCluster() as pg: pg.url  ->  postgresql:///drilldyn?host=/tmp/...&user=drilldyn

find_bin() is None on a machine without PostgreSQL: callers then print a loud SKIP."""
import glob
import os
import shutil
import signal
import subprocess
import tempfile
import time

USER = "drilldyn"  # the cluster's superuser (trust auth on its private socket)


def find_bin():
    """The directory holding initdb and postgres, or None."""
    env = os.environ.get("DRILLDYN_PG_BIN")
    cands = [env] if env else []
    cands += sorted(glob.glob("/usr/lib/postgresql/*/bin"), reverse=True)
    w = shutil.which("initdb")
    if w:
        cands.append(os.path.dirname(w))
    for d in cands:
        if d and os.access(os.path.join(d, "initdb"), os.X_OK) and \
                os.access(os.path.join(d, "postgres"), os.X_OK):
            return d
    return None


def skip_message():
    return ("SKIP: PostgreSQL is not installed (no initdb/postgres under /usr/lib/postgresql/*/bin); "
            "the shared-store tests did NOT run. Install it with: sh mk/deps.sh")


class PgCluster:
    def __init__(self, bindir=None):
        self.bindir = bindir or find_bin()
        if not self.bindir:
            raise RuntimeError(skip_message())
        self.tmp = tempfile.mkdtemp(prefix="drilldyn-pg-")
        os.chmod(self.tmp, 0o755)
        self.data = os.path.join(self.tmp, "data")
        self.sock = os.path.join(self.tmp, "sock")
        os.mkdir(self.sock)
        self.log = os.path.join(self.tmp, "postgres.log")
        self.proc = None
        self.as_user = None
        if os.geteuid() == 0:
            self.as_user = "nobody"
            for p in (self.tmp, self.sock):
                shutil.chown(p, self.as_user)
        self.url = "postgresql:///drilldyn?host=%s&user=%s" % (self.sock, USER)

    def _cmd(self, args):
        return (["runuser", "-u", self.as_user, "--"] + args) if self.as_user else args

    def start(self, timeout=60):
        r = subprocess.run(self._cmd([os.path.join(self.bindir, "initdb"), "-D", self.data,
                                      "-U", USER, "--auth=trust", "--no-sync", "-E", "UTF8",
                                      "--locale=C"]),
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, cwd=self.tmp)
        if r.returncode != 0:
            raise RuntimeError("initdb failed: " + r.stdout.decode(errors="replace")[-2000:])
        self._run_postgres(timeout)
        if not self._psql_ok("postgres", "CREATE DATABASE drilldyn"):
            raise RuntimeError("cannot create the database: " + self.log_text()[-2000:])
        return self

    def _run_postgres(self, timeout):
        logf = open(self.log, "ab")
        if self.as_user:
            shutil.chown(self.log, self.as_user)
        # small and quick: a test cluster, durable commits kept (fsync settings default)
        self.proc = subprocess.Popen(
            self._cmd([os.path.join(self.bindir, "postgres"), "-D", self.data, "-k", self.sock,
                       "-c", "listen_addresses=", "-c", "max_connections=60",
                       "-c", "shared_buffers=32MB", "-c", "unix_socket_permissions=0777"]),
            stdout=logf, stderr=logf, cwd=self.tmp)
        logf.close()
        end = time.time() + timeout
        while time.time() < end:
            if self.proc.poll() is not None:
                raise RuntimeError("postgres exited: " + self.log_text()[-2000:])
            if self._psql_ok("postgres", "SELECT 1"):
                break
            time.sleep(0.2)
        else:
            raise RuntimeError("postgres did not start: " + self.log_text()[-2000:])

    def _signal(self, sig):
        """Signals the postmaster itself (its pid file's first line): runuser, our child,
        does not pass every signal on."""
        try:
            with open(os.path.join(self.data, "postmaster.pid")) as f:
                os.kill(int(f.readline()), sig)
            return True
        except (OSError, ValueError):
            return False

    def halt(self):
        """Stops the server (fast shutdown: clients are disconnected), keeping its data."""
        if self.proc and self.proc.poll() is None:
            if not self._signal(signal.SIGINT):
                self.proc.terminate()
            self.proc.wait(30)
        self.proc = None

    def resume(self, timeout=60):
        """Starts the halted server again on the same data and socket."""
        self._run_postgres(timeout)

    def _psql_ok(self, db, sql):
        psql = os.path.join(self.bindir, "psql")
        r = subprocess.run([psql, "-h", self.sock, "-U", USER, "-d", db, "-v", "ON_ERROR_STOP=1",
                            "-qAtc", sql], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        return r.returncode == 0

    def psql(self, sql, db="drilldyn"):
        """Output of one SQL command (psql -At), raising on error."""
        psql = os.path.join(self.bindir, "psql")
        r = subprocess.run([psql, "-h", self.sock, "-U", USER, "-d", db, "-v", "ON_ERROR_STOP=1",
                            "-qAtc", sql], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        if r.returncode != 0:
            raise RuntimeError("psql: " + r.stderr.decode(errors="replace"))
        return r.stdout.decode().strip()

    def log_text(self):
        try:
            with open(self.log, "rb") as f:
                return f.read().decode(errors="replace")
        except OSError:
            return ""

    def stop(self):
        if self.proc and self.proc.poll() is None:
            if not self._signal(signal.SIGINT):  # fast shutdown
                self.proc.terminate()
            try:
                self.proc.wait(20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.proc = None
        shutil.rmtree(self.tmp, ignore_errors=True)

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()
