"""tests/http/test_add_kind.py: the steps of docs/ARCHITECTURE.md "How to add a kind" are
complete: followed literally in a copy of the tree, they give a kind the server lists, runs
and refuses bad input for, with no other edit.

The files of a clone (git ls-files) are copied to a temporary folder; the test writes
api/kind_toy.c (step 1: one parameter row, a length; normalise by api_params_read; run by
api_params_copy, echoing the length in SI; cost), appends its declarations to api/kinds.h
(step 2) and one row to the table of api/kinds.c (step 3), then builds only the server
(make build/drilldyn, -O0, -j2; nothing reused from build/), starts it and checks that
GET /api/v1/kinds lists toy.echo with a schema generated from the row, that a job of it
runs to the echoed value, and that a bad value is a 422 naming params.length. Then it builds
and runs the copy's tests that derive from the kind table (tests/api/test_kinds_run: the
example runs, its headlines and CSV; tests/api/test_params: the generated schema and the
canonical round trip), which must pass for the toy kind with no test edited."""
import os
import shutil
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import drilldyn_http  # noqa: E402
from drilldyn_http import check, done, is_error, SLOW  # noqa: E402

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))

# Step 1: the kind's file.
KIND_FILE = r'''/* api/kind_toy.c: kind toy.echo, the toy kind of tests/http/test_add_kind.py: one length
 * parameter, echoed in SI. Written by following docs/ARCHITECTURE.md "How to add a kind". */
#include "kinds.h"
#include "params.h"

typedef struct {
	double length; /* m */
} toy_params;

const api_param api_toy_params[] = {
    {"length", API_P_QUANTITY, API_DIM_LENGTH, API_P_REQUIRED | API_P_LO_OPEN, 0, 1e4, 0, NULL, NULL,
     API_P_AT(toy_params, length), "a length, echoed in metres"},
    API_PARAM_END};

const char api_toy_example[] = "{\"kind\":\"toy.echo\",\"params\":{\"length\":\"12 in\"}}";

int api_toy_normalise(const api_kind *k, const api_model *model, const json_t *params, json_t **canon,
		      api_error *err)
{
	api_path p;
	toy_params tp;
	api_path_init(&p, "params");
	return api_params_read(k->params, params, &p, canon, &tp, err);
}

int api_toy_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
		api_error *err)
{
	toy_params tp;
	api_params_copy(k->params, canon, &tp);
	*result = json_pack("{s:f,s:{s:s}}", "length_m", tp.length, "units", "length_m", "m");
	if (!*result) {
		api_error_set(err, 500, "engine_error", "", "%s: out of memory", k->name);
		return -1;
	}
	return 0;
}

double api_toy_cost(const api_kind *k, const api_model *model, const json_t *canon)
{
	return 1e-3; /* a JSON echo: no computation */
}

const api_headline api_toy_headlines[] = {{"length_m", "length_m", API_HEADLINE_VALUE, NULL},
					   {NULL, NULL, API_HEADLINE_VALUE, NULL}};
'''

# Step 2: the declarations in kinds.h.
DECLS = r'''
/* kind_toy.c: toy.echo (tests/http/test_add_kind.py). */
extern const struct api_param api_toy_params[];
extern const char api_toy_example[];
extern const api_headline api_toy_headlines[];
int api_toy_normalise(const api_kind *k, const api_model *model, const json_t *params, json_t **canon,
		      api_error *err);
int api_toy_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
		api_error *err);
double api_toy_cost(const api_kind *k, const api_model *model, const json_t *canon);
'''

# Step 3: one row of the kind table.
ROW = ('\t{"toy.echo", "Echoes a length in SI (the toy kind of test_add_kind)", api_toy_params, NULL, '
       'api_toy_example, API_KIND_NO_MODEL, api_toy_normalise, api_toy_run, NULL, NULL, api_toy_cost, '
       'api_toy_headlines, NULL},\n')

tmp = tempfile.mkdtemp(prefix="drilldyn-addkind-")
copy = os.path.join(tmp, "drilldyn")
srv = None
try:
    out = subprocess.run(["git", "-C", ROOT, "ls-files", "-co", "--exclude-standard", "-z"],
                         capture_output=True, check=True).stdout.decode()
    files = [f for f in out.split("\0") if f and os.path.isfile(os.path.join(ROOT, f))]
    for f in files:
        dst = os.path.join(copy, f)
        os.makedirs(os.path.dirname(dst), exist_ok=True)
        shutil.copy2(os.path.join(ROOT, f), dst)
    check("the copy holds the tree's files and no build output",
          os.path.isfile(os.path.join(copy, "api", "kinds.c")) and not os.path.exists(os.path.join(copy, "build")),
          len(files))

    with open(os.path.join(copy, "api", "kind_toy.c"), "w") as f:
        f.write(KIND_FILE)
    kh = os.path.join(copy, "api", "kinds.h")
    text = open(kh).read()
    i = text.rindex("#endif")
    with open(kh, "w") as f:
        f.write(text[:i] + DECLS + "\n" + text[i:])
    kc = os.path.join(copy, "api", "kinds.c")
    text = open(kc).read()
    start = text.index("static const api_kind kinds[] = {")
    end = text.index("\n};", start) + 1  # the table's closing line
    with open(kc, "w") as f:
        f.write(text[:end] + ROW + text[end:])

    env = dict(os.environ)
    for k in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL"):
        env.pop(k, None)
    t0 = time.time()
    mk = subprocess.run(["make", "-j2", "--no-print-directory", "OPT=-O0", "build/drilldyn"],
                        cwd=copy, env=env, capture_output=True, text=True, timeout=600 * SLOW)
    print("# build of the copy's server: %.0f s" % (time.time() - t0))
    check("the copy with the toy kind builds (no other file edited)", mk.returncode == 0, mk.stderr[-1500:])

    drilldyn_http.BIN = os.path.join(copy, "build", "drilldyn")
    srv = drilldyn_http.Server().start()
    st, doc, _ = srv.json("GET", "/api/v1/kinds")
    rows = {r["kind"]: r for r in (doc or {}).get("kinds", [])}
    toy = rows.get("toy.echo", {})
    check("GET /api/v1/kinds lists toy.echo", st == 200 and "toy.echo" in rows, sorted(rows))
    sch = toy.get("params_schema", {})
    prop = sch.get("properties", {}).get("length", {})
    check("its schema is generated from the row (closed object, length required, a length in m > 0)",
          sch.get("additionalProperties") is False and sch.get("required") == ["length"]
          and prop.get("x-dimension") == "length" and prop.get("x-unit") == "m"
          and prop.get("exclusiveMinimum") == 0 and prop.get("maximum") == 1e4, sch)
    check("its example is served", toy.get("example") == {"kind": "toy.echo", "params": {"length": "12 in"}},
          toy.get("example"))

    st, job, _ = srv.submit({"kind": "toy.echo", "params": {"length": "12 in"}}, wait=30)
    check("a toy.echo job is accepted and runs", st == 201 and job.get("status") == "succeeded", (st, job))
    st, res, _ = srv.json("GET", "/api/v1/jobs/%s/result" % job.get("id"))
    # 12 in = 0.3048 m exactly (the inch is 0.0254 m by definition); canonical numbers carry 12
    # significant digits, so 1e-12 relative
    got = (res or {}).get("length_m")
    check("its result echoes the length in SI (12 in = 0.3048 m)",
          st == 200 and isinstance(got, float) and abs(got - 0.3048) <= 1e-12 * 0.3048, (st, res))

    st, body, _ = srv.submit({"kind": "toy.echo", "params": {"length": "-3 m"}})
    check("a negative length is 422 invalid_value at params.length",
          st == 422 and is_error(body, "invalid_value", "params.length"), (st, body))
    st, body, _ = srv.submit({"kind": "toy.echo", "params": {"length": "3 kg"}})
    check("a mass for the length is 422 at params.length", st == 422 and is_error(body, path="params.length"),
          (st, body))
    st, body, _ = srv.submit({"kind": "toy.echo", "params": {}})
    check("no length is 422 missing_field at params.length",
          st == 422 and is_error(body, "missing_field", "params.length"), (st, body))
    st, body, _ = srv.submit({"kind": "toy.echo", "params": {"length": 1, "width": 2}})
    check("an unknown parameter is 422 unknown_field at params.width",
          st == 422 and is_error(body, "unknown_field", "params.width"), (st, body))

    # The table-driven api tests of the copy take the toy kind in with no edit of theirs.
    progs = ["build/tests/api/test_kinds_run", "build/tests/api/test_params"]
    mk = subprocess.run(["make", "-j2", "--no-print-directory", "OPT=-O0"] + progs,
                        cwd=copy, env=env, capture_output=True, text=True, timeout=600 * SLOW)
    check("the copy's table-driven api tests build", mk.returncode == 0, mk.stderr[-1500:])
    for prog in progs:
        run = subprocess.run([os.path.join(copy, prog)], cwd=copy, capture_output=True, text=True,
                             timeout=300 * SLOW)
        toy_lines = [l for l in run.stdout.splitlines() if "toy.echo" in l]
        check("%s passes with the toy kind, which it tests (%d lines name toy.echo)"
              % (os.path.basename(prog), len(toy_lines)),
              run.returncode == 0 and toy_lines and not any(l.startswith("not ok") for l in toy_lines),
              [l for l in run.stdout.splitlines() if l.startswith("not ok")][:5] or run.stderr[-500:])
finally:
    if srv:
        srv.stop()
    shutil.rmtree(tmp, ignore_errors=True)
done()
