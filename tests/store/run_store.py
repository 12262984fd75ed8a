"""tests/store/run_store.py BUILD: runs the store conformance suite (BUILD/tests/store/
test_store) against SQLite and against a throw-away PostgreSQL cluster of its own. Without
PostgreSQL on the machine the second run is skipped with a loud message (stdout and stderr)."""
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import pg_cluster  # noqa: E402

build = sys.argv[1] if len(sys.argv) > 1 else "build"
exe = os.path.join(build, "tests", "store", "test_store")
status = 0
with tempfile.TemporaryDirectory(prefix="drilldyn-store-") as d:
    status |= subprocess.call([exe, "sqlite", d])
if pg_cluster.find_bin() is None:
    msg = pg_cluster.skip_message()
    print("# " + msg, flush=True)
    sys.stderr.write("\n*** %s ***\n\n" % msg)
else:
    with pg_cluster.PgCluster() as pg, tempfile.TemporaryDirectory(prefix="drilldyn-store-") as d:
        rc = subprocess.call([exe, pg.url, d])
        if rc:
            sys.stderr.write(pg.log_text()[-4000:])
        status |= rc
sys.exit(1 if status else 0)
