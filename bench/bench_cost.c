/* bench/bench_cost.c: the cost estimates (api_job_spec.cost, what admission, job_cost_max and
 * key_cost_budget use) against measured run times: each kind's example and heavier variants
 * run in this process (api_job_run, one core: CPU time, so a loaded machine does not skew
 * it). Prints estimate, measured and their ratio per case and the worst ratio per kind; a
 * case outside 2x prints FAIL and the program exits 1 (issue 19). */
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "api.h"
#include "logfile.h"

/* Cases below this CPU time (estimated and measured) are reported, not judged: the fixed
 * cost of parsing and serialising, a few ms, is below what admission needs to resolve. */
#define COST_FLOOR_S 0.02
/* The band every judged case must be in (issue 19: "within 2x"). */
#define COST_BAND 2.0

/* The identify.* estimates cannot see the log (they are made before it is read): they
 * assume a log of this many rows. Their cases run on synthetic logs of `rows` rows and the
 * measured time is scaled linearly to this size (two sizes per kind show the scaling). */
#define COST_ID_ROWS ((double)API_LOG_MAX_ROWS / 4.0)

/* A variant of a kind's example: params merged over the example's (JSON text, "{}" for the
 * example itself); rows > 0: an identify.* case on a synthetic log of that many rows. */
typedef struct {
	const char *kind;
	const char *params;
	int rows;
} cost_case;

static const cost_case cases[] = {
	{"modal.axial", "{}", 0},
	{"modal.axial", "{\"modes\": 40, \"max_frequency\": \"400 Hz\"}", 0},
	{"modal.axial", "{\"modes\": 200, \"shape_points\": 1000, \"max_frequency\": \"1000 Hz\"}", 0},
	{"modal.torsional", "{}", 0},
	{"modal.torsional", "{\"modes\": 40, \"max_frequency\": \"400 Hz\"}", 0},
	{"modal.torsional", "{\"modes\": 200, \"shape_points\": 1000, \"max_frequency\": \"1000 Hz\"}", 0},
	{"modal.lateral", "{}", 0},
	{"modal.lateral", "{\"modes\": 20}", 0},
	{"campbell.lateral", "{}", 0},
	{"campbell.lateral", "{\"points\": 40}", 0},
	{"buckling", "{}", 0},
	{"buckling", "{\"loads\": 12}", 0},
	{"response.frequency", "{}", 0},
	{"response.frequency", "{\"frequency\": {\"min\": \"0.1 Hz\", \"max\": \"30 Hz\", \"points\": 4000}}", 0},
	{"response.frequency", "{\"frequency\": {\"min\": \"0.1 Hz\", \"max\": \"30 Hz\", \"points\": 20000}}", 0},
	{"response.time", "{}", 0},
	{"response.time", "{\"duration\": \"40 s\"}", 0},
	{"shock_absorber", "{}", 0},
	{"shock_absorber", "{\"frequency\": {\"min\": \"0.1 Hz\", \"max\": \"30 Hz\", \"points\": 1200}}", 0},
	{"shock_absorber", "{\"frequency\": {\"min\": \"0.1 Hz\", \"max\": \"30 Hz\", \"points\": 5000}, \"operating\": {\"band_points\": 400}}", 0},
	{"identify.surface", "{}", 50000},
	{"identify.surface", "{}", 200000},
	{"whirl.kinematics", "{}", 0},
	{"whirl.kinematics", "{\"points\": 10000}", 0},
	{"whirl.lumped", "{}", 0},
	{"whirl.lumped", "{\"duration\": \"80 s\"}", 0},
	{"whirl.fem", "{}", 0},
	{"whirl.fem", "{\"duration\": \"8 s\"}", 0},
	{"whirl.fem", "{\"tolerance\": 1e-6}", 0},
	{"identify.whirl", "{}", 50000},
	{"identify.whirl", "{}", 200000},
	{"torsional.stick_slip", "{}", 0},
	{"torsional.stick_slip", "{\"duration\": \"30 s\"}", 0},
	{"torsional.stick_slip", "{\"duration\": \"30 s\", \"tolerance\": 0.005}", 0},
};
#define NCASES (sizeof cases / sizeof cases[0])

extern void openblas_set_num_threads(int n) __attribute__((weak));

static double cpu_s(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
	return ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* The kind's example request from GET /api/v1/kinds (a new reference), or NULL. */
static json_t *example_of(json_t *kinds, const char *kind)
{
	size_t i;
	json_t *k;
	json_array_foreach(json_object_get(kinds, "kinds"), i, k)
		if (strcmp(json_string_value(json_object_get(k, "kind")), kind) == 0)
			return json_deep_copy(json_object_get(k, "example"));
	return NULL;
}

/* A synthetic log of rows rows at 1 kHz in dir/id, with the columns the kind's example
 * maps: surface t, hookload (kN), acc (m/s2) (a 2 Hz load); whirl time, ax1, ax2, ay (g)
 * (a 1 Hz rotation with a 3 Hz whirl). 0 or -1. */
static int write_log(const char *dir, const char *id, int whirl, int rows)
{
	char path[4096];
	snprintf(path, sizeof path, "%s/%s", dir, id);
	FILE *f = fopen(path, "w");
	if (!f)
		return -1;
	fputs(whirl ? "time,ax1,ax2,ay\n" : "t,hookload,acc\n", f);
	for (int i = 0; i < rows; i++) {
		double t = i * 1e-3, a = 6.283185307179586 * t;
		if (whirl)
			fprintf(f, "%.4f,%.6g,%.6g,%.6g\n", t, 0.2 * cos(a) + 0.05 * cos(3 * a),
				-0.2 * cos(a) + 0.05 * cos(3 * a), 0.1 * sin(3 * a));
		else
			fprintf(f, "%.4f,%.6g,%.6g\n", t, 1000 + 20 * sin(2 * a), 0.3 * sin(2 * a));
	}
	return fclose(f) == 0 ? 0 : -1;
}

/* Runs one case: its estimate into *est and its CPU seconds (the least of up to 3 runs
 * for short ones) into *meas. 0, or -1 with a message printed. */
static int run_case(json_t *kinds, const cost_case *c, const char *uploads, double *est,
		    double *meas)
{
	int result = -1;
	api_job_spec spec;
	api_error err;
	char *body = NULL, *res = NULL;
	memset(&spec, 0, sizeof spec);
	json_t *req = example_of(kinds, c->kind), *patch = json_loads(c->params, 0, NULL);
	json_t *params = json_object_get(req, "params");
	if (!req || !patch || !params || json_object_update_recursive(params, patch) != 0) {
		printf("%-22s %s: cannot build the request\n", c->kind, c->params);
		goto out;
	}
	if (json_object_get(params, "upload"))
		json_object_set_new(params, "upload",
				    json_string(strcmp(c->kind, "identify.surface") == 0 ? "0123abcd"
											: "0123abce"));
	body = json_dumps(req, JSON_COMPACT);
	if (!body || api_job_prepare(body, strlen(body), &spec, &err) != 0) {
		printf("%-22s %s: refused: %s\n", c->kind, c->params, body ? err.message : "oom");
		goto out;
	}
	*est = spec.cost;
	*meas = 1e30;
	if (c->rows > 0 && write_log(uploads, strcmp(c->kind, "identify.surface") == 0 ? "0123abcd"
										 : "0123abce",
				     strcmp(c->kind, "identify.whirl") == 0, c->rows) != 0) {
		printf("%-22s cannot write the log\n", c->kind);
		goto out;
	}
	for (int rep = 0; rep < 3; rep++) {
		double t0 = cpu_s();
		int rc = api_job_run(spec.canonical, uploads, NULL, &res, &err);
		double t = cpu_s() - t0;
		free(res);
		res = NULL;
		if (rc != 0) {
			printf("%-22s %s: failed: %s\n", c->kind, c->params, err.message);
			goto out;
		}
		if (c->rows > 0)
			t *= COST_ID_ROWS / c->rows; /* to the size the estimate assumes */
		if (t < *meas)
			*meas = t;
		if (t > 0.5)
			break; /* long enough to be measured once */
	}
	result = 0;
out:
	api_job_spec_free(&spec);
	free(body);
	json_decref(req);
	json_decref(patch);
	return result;
}

int main(void)
{
	char dir[] = "/tmp/drilldyn-bench-cost-XXXXXX";
	int failed = 0;
	if (openblas_set_num_threads)
		openblas_set_num_threads(1);
	json_t *kinds = json_loads(api_kinds_json(), 0, NULL);
	if (!kinds || !mkdtemp(dir)) {
		fprintf(stderr, "bench_cost: cannot start\n");
		return 1;
	}
	printf("# cost estimates against CPU time on this machine (one core); ratio = measured /"
	       " estimate, judged within %gx when either is >= %g s\n", COST_BAND, COST_FLOOR_S);
	printf("%-22s %-48s %10s %10s %7s\n", "kind", "params over the example", "estimate_s",
	       "measured_s", "ratio");
	const char *last = "";
	double lo = 0, hi = 0;
	int judged = 0;
	for (size_t i = 0; i <= NCASES; i++) {
		if (i == NCASES || strcmp(cases[i].kind, last) != 0) {
			if (last[0] && judged)
				printf("%-22s per kind: ratio %.2f .. %.2f%s\n", last, lo, hi,
				       lo < 1 / COST_BAND || hi > COST_BAND ? "  FAIL" : "");
			else if (last[0])
				printf("%-22s per kind: every case below the %g s floor\n", last,
				       COST_FLOOR_S);
			if (i == NCASES)
				break;
			last = cases[i].kind;
			lo = 1e30;
			hi = 0;
			judged = 0;
		}
		double est = 0, meas = 0;
		if (run_case(kinds, &cases[i], dir, &est, &meas) != 0) {
			printf("FAIL %s %s\n", cases[i].kind, cases[i].params);
			failed++;
			continue;
		}
		double ratio = est > 0 ? meas / est : 1e30;
		int judge = est >= COST_FLOOR_S || meas >= COST_FLOOR_S;
		int bad = judge && (ratio < 1 / COST_BAND || ratio > COST_BAND);
		if (judge) {
			judged = 1;
			lo = ratio < lo ? ratio : lo;
			hi = ratio > hi ? ratio : hi;
		}
		failed += bad;
		char what[64];
		if (cases[i].rows)
			snprintf(what, sizeof what, "%d-row log, scaled to %.0f rows", cases[i].rows,
				 COST_ID_ROWS);
		printf("%-22s %-48.48s %10.4f %10.4f %7.2f%s\n", cases[i].kind,
		       cases[i].rows ? what : cases[i].params, est, meas, ratio,
		       bad ? "  FAIL" : judge ? "" : "  (below the floor)");
		fflush(stdout);
	}
	printf("bench_cost: %d case(s) outside %gx%s\n", failed, COST_BAND, failed ? "  FAIL" : "");
	char path[4200];
	snprintf(path, sizeof path, "%s/0123abcd", dir);
	unlink(path);
	snprintf(path, sizeof path, "%s/0123abce", dir);
	unlink(path);
	rmdir(dir);
	json_decref(kinds);
	return failed ? 1 : 0;
}
