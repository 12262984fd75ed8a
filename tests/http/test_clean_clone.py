"""tests/http/test_clean_clone.py: the tests need nothing outside the repository.

How it proves it, and why this way (strace-free and cheap enough for make test):
- The files a clone would get (git ls-files: tracked and untracked-but-not-ignored, as they
  are in the working tree now) are copied into a fresh temporary folder that has no
  siblings, on a file system root other than the repository's, so a relative path such as
  ../../shared/cases leads nowhere.
- The build's library objects and test programs are copied along with their times, except
  the programs that use the compiled-in tests/cases path (DRILLDYN_TEST_CASES): those are
  compiled again in the copy, so their path is the copy's. A kept program that read a file
  of the original tree would fail below, since the original is hidden.
- The test programs then run inside a private mount namespace (unshare -rm) where an empty
  tmpfs covers the top-level folder that holds the original repository (e.g. /work or
  /root), so an absolute path into the original tree or beside it (the thesis cases once
  lived in /work/shared/cases) cannot be read either; DRILLDYN_CASES is unset and HOME is
  the empty temporary folder. A program that reads a file from outside the copy fails.
- Cost: the engine and api programs together take minutes of pure computation. Those that
  read data files (the thesis cases, logs) and the quick ones run to the end; the others
  (pure computation, about 90 % of the time) run for their first TIME_CAP seconds only, and
  every line they print by then must be "ok".
When unshare is unavailable (no user namespaces), the programs still run in the copy, so
relative paths are proven absent, and the output says the absolute-path proof was skipped."""
import os
import shutil
import subprocess
import sys
import tarfile
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from drilldyn_http import check, done, SLOW  # noqa: E402

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
BIN = os.path.abspath(os.path.join(ROOT, os.environ.get("DRILLDYN_BIN", "build/drilldyn")))
BUILD = os.path.relpath(os.path.dirname(BIN), ROOT)
# run to the end: every program that reads a data file (the thesis cases, logs) and the
# quick ones; the others (pure computation, about 90 % of the engine and api tests' time)
# run for their first TIME_CAP seconds
FULL_PROGRAMS = {"test_validate", "test_modal", "test_lateral_api", "test_whirl_api", "test_logfile",
                 "test_bar", "test_contact", "test_ode", "test_whirl_kin", "test_canonical",
                 "test_chaos", "test_model", "test_mutate", "test_units", "test_shock"}
TIME_CAP = 2  # s, not stretched by SLOW: it bounds the cost, not a wait on progress

top = "/" + ROOT.strip("/").split("/")[0]
base = next(d for d in ("/tmp", "/var/tmp", "/dev/shm") if d != top and os.path.isdir(d))
tmp = tempfile.mkdtemp(prefix="drilldyn-clone-", dir=base)
copy = os.path.join(tmp, "drilldyn")
try:
    # ---- the files of a clone -----------------------------------------------------------
    try:
        out = subprocess.run(["git", "-C", ROOT, "ls-files", "-co", "--exclude-standard", "-z"],
                             capture_output=True, check=True).stdout.decode()
        files = [f for f in out.split("\0") if f and os.path.isfile(os.path.join(ROOT, f))]
    except (OSError, subprocess.CalledProcessError):
        files = []  # not a git checkout: everything but build output and dependencies
        for d, dirs, names in os.walk(ROOT):
            dirs[:] = [x for x in dirs if d != ROOT or x not in (".git", "node_modules", "var")
                       and not x.startswith("build")]
            files += [os.path.relpath(os.path.join(d, n), ROOT) for n in names]
    check("the repository lists its files", len(files) > 50, len(files))
    arc = os.path.join(tmp, "tree.tar")
    with tarfile.open(arc, "w") as t:
        for f in files:
            t.add(os.path.join(ROOT, f), f, recursive=False)
        bdir = os.path.join(ROOT, BUILD)
        for d, dirs, names in os.walk(bdir):
            rel = os.path.relpath(d, ROOT)
            dirs[:] = [x for x in dirs if not (d == bdir and x in ("bench", "screenshots"))]
            for n in names:
                # the programs that name the cases folder (DRILLDYN_TEST_CASES) are built
                # again, so theirs is the copy's; the others are kept with their times (one
                # that read a file of the original tree would fail below, as it is hidden)
                src = os.path.join(ROOT, "tests", os.path.basename(d), n + ".c")
                names_cases = os.path.isfile(src) and "DRILLDYN_TEST_CASES" in open(src, errors="replace").read()
                if n.endswith((".o", ".d", ".a")) or (rel.startswith(os.path.join(BUILD, "tests", ""))
                                                     and not names_cases):
                    t.add(os.path.join(d, n), os.path.join(rel, n), recursive=False)
    with tarfile.open(arc) as t:
        t.extractall(copy)
    os.unlink(arc)
    check("the copy has no siblings", os.listdir(tmp) == ["drilldyn"], os.listdir(tmp))

    # ---- build the test programs in the copy --------------------------------------------
    env = dict(os.environ)
    env.pop("DRILLDYN_CASES", None)
    env.pop("MAKEFLAGS", None)
    env.pop("MFLAGS", None)
    t0 = time.time()
    mk = subprocess.run(["make", "-j2", "--no-print-directory", "BUILD=" + BUILD, "test-programs"],
                        cwd=copy, env=env, capture_output=True, text=True, timeout=600 * SLOW)
    print("# build in the copy: %.0f s" % (time.time() - t0))
    check("the copy builds its test programs", mk.returncode == 0, mk.stderr[-800:])
    progs = []
    for sub in ("engine", "api"):
        d = os.path.join(copy, BUILD, "tests", sub)
        progs += sorted(os.path.join(BUILD, "tests", sub, p) for p in os.listdir(d)) if os.path.isdir(d) else []
    check("the copy has the engine and api test programs", len(progs) >= 20, len(progs))

    # ---- run them with the original tree hidden -------------------------------------------
    runner = ["sh", "-c", 'cd "$1" || exit 9; shift; for p in "$@"; do echo "# program $p"; '
              'case "$p" in *@*) timeout %d "./${p%%@*}" || [ $? -eq 124 ];; *) "./$p";; esac '
              '|| echo "not ok - $p exited with status $?"; done' % TIME_CAP, "runner", copy]
    args = [p if os.path.basename(p) in FULL_PROGRAMS else p + "@" for p in progs]
    hidden = subprocess.run(["unshare", "-rm", "sh", "-c",
                             'mount -t tmpfs tmpfs "$1" && [ ! -e "$2" ] && echo hidden', "x", top,
                             os.path.join(ROOT, "Makefile")], capture_output=True, text=True)
    ns = hidden.returncode == 0 and "hidden" in hidden.stdout
    if ns:
        cmd = ["unshare", "-rm", "sh", "-c", 'mount -t tmpfs tmpfs "$0" && exec "$@"', top] + runner + args
    else:
        print("# unshare -rm unavailable (%s): absolute paths outside the copy not hidden"
              % hidden.stderr.strip()[:200])
        cmd = runner + args
    if ns:
        check("the original tree is hidden from the copy's tests (tmpfs over %s)" % top, ns)
    env["HOME"] = tmp
    t0 = time.time()
    r = subprocess.run(cmd, cwd=copy, env=env, capture_output=True, text=True, timeout=900 * SLOW)
    print("# programs: %.0f s" % (time.time() - t0))
    lines = r.stdout.splitlines()
    oks = [ln for ln in lines if ln.startswith("ok")]
    bad = [ln for ln in lines if ln.startswith("not ok")]
    check("the copy's engine and api tests pass with nothing beside them (%d ok)" % len(oks),
          not bad and len(oks) > 500, (bad[:5], r.stderr[-500:]))
finally:
    shutil.rmtree(tmp, ignore_errors=True)
done()
