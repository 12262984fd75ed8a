/* tests/api/test_critical.c: the critical_speeds kind end to end through api/api.h, against
 * the closed form of a uniform pinned-pinned rotating Timoshenko shaft under a uniform
 * compression, and the critical speeds campbell.lateral carries (the same code). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <jansson.h>

#include "api.h"
#include "check.h"

/* ---- the closed form ---------------------------------------------------------------------
 * Pinned-pinned shaft, mode w = W sin(k x), psi = Psi cos(k x), k = n pi / L. From the
 * functional of engine/lateral.h (per direction: the gyroscopic term is rho I (Om^2 - 2 S Om)
 * psi^2 with Om signed) the 2x2 determinant is
 *   (A0 - m Om^2)(D0 - rhoI (Om^2 - 2 S Om)) - ks^2 k^2,  A0 = (ks - P) k^2, D0 = EI k^2 + ks.
 * A critical speed of order o in direction sigma has Om = sigma o S, so with X = S^2 the
 * determinant is a quadratic A1 D1 X^2 - (A0 D1 + A1 D0) X + A0 D0 - ks^2 k^2 = 0,
 * A1 = m o^2, D1 = rhoI (o^2 - 2 sigma o): its smallest positive root is the bending branch's
 * critical speed (the other root is the shear branch, far above). Closed, no iteration. */
typedef struct {
	double L, ei, ks, m, rot;
} shaft;

static double critical_rpm(const shaft *s, int n, int order, int sigma, double P)
{
	double k = n * M_PI / s->L, o = order;
	double A0 = (s->ks - P) * k * k, D0 = s->ei * k * k + s->ks, C = s->ks * s->ks * k * k;
	double A1 = s->m * o * o, D1 = s->rot * (o * o - 2.0 * sigma * o);
	double a = A1 * D1, b = -(A0 * D1 + A1 * D0), c = A0 * D0 - C, X;
	if (fabs(a) < 1e-300) {
		X = -c / b;
	} else {
		double disc = sqrt(b * b - 4 * a * c);
		/* the root of smaller |X| without cancellation: 2c / (-b -+ disc) */
		double q = -0.5 * (b + copysign(disc, b));
		double x1 = q / a, x2 = c / q;
		X = (x1 > 0 && (x1 < x2 || !(x2 > 0))) ? x1 : x2;
	}
	return sqrt(X) * 60.0 / (2.0 * M_PI);
}

/* 30 m of 8 in x 2.8125 in collar: first pinned-pinned mode near 29 rpm, so that orders 1
 * and 3 cross four and eight modes below 500 rpm. */
#define SH_L  30.0
#define SH_DO 0.2032
#define SH_DI 0.0714375
static shaft the_shaft(void)
{
	double ro = SH_DO / 2, ri = SH_DI / 2, A = M_PI * (ro * ro - ri * ri);
	double In = M_PI / 4 * (pow(ro, 4) - pow(ri, 4));
	shaft s = {SH_L, 210e9 * In, 0.5 * 81e9 * A, 7800 * A, 7800 * In};
	return s;
}

static char *request(const char *kind, const char *params)
{
	static const char fmt[] =
	    "{\"kind\":\"%s\",\"model\":{\"material\":{\"youngs_modulus\":\"210 GPa\","
	    "\"shear_modulus\":\"81 GPa\",\"density\":\"7800 kg/m3\",\"poisson_ratio\":0.3,"
	    "\"shear_coefficient\":0.5},\"sections\":[{\"name\":\"collar\",\"length\":%.17g,"
	    "\"outer_diameter\":%.17g,\"inner_diameter\":%.17g}],"
	    "\"top\":{\"lateral\":{\"boundary\":\"pinned\"}},\"bit\":{\"lateral\":\"pinned\"}},"
	    "\"params\":%s}";
	size_t n = strlen(fmt) + strlen(kind) + strlen(params) + 100;
	char *b = malloc(n);
	if (b)
		snprintf(b, n, fmt, kind, SH_L, SH_DO, SH_DI, params);
	return b;
}

/* prepare + run; the parsed result (new reference) or NULL (reported). csv: the CSV text
 * (caller frees) when wanted. */
static json_t *run(const char *body, const char *name, char **csv)
{
	api_job_spec spec;
	api_error err;
	char *res = NULL;
	json_t *j = NULL;
	memset(&err, 0, sizeof err);
	memset(&spec, 0, sizeof spec);
	if (!body || api_job_prepare(body, strlen(body), &spec, &err) != 0) {
		CHECK(0, "%s: prepared (%s at %s: %s)", name, err.code, err.path, err.message);
		return NULL;
	}
	double t0 = eng_now();
	clock_t c0 = clock();
	int rc = api_job_run(spec.canonical, "/nonexistent", NULL, &res, &err);
	double dt = eng_now() - t0, cpu = (double)(clock() - c0) / CLOCKS_PER_SEC;
	CHECK(rc == 0 && res, "%s: runs in %.3f s (%.3f s CPU, estimated %.3f s) %s", name, dt, cpu, spec.cost,
	      rc ? err.message : "");
	/* the cost is seconds on one core: checked against the CPU time, which a loaded machine
	 * does not stretch as it does the wall clock (the other kinds' models are their own) */
	if (strcmp(spec.kind, "critical_speeds") == 0)
		CHECK(cpu <= spec.cost, "%s: the cost estimate (%.3f s) covers the run (%.3f s CPU)", name, spec.cost,
		      cpu);
	if (res)
		j = json_loads(res, JSON_REJECT_DUPLICATES, NULL);
	if (res && csv && api_result_csv(spec.kind, res, csv, &err) != 0)
		*csv = NULL;
	free(res);
	api_job_spec_free(&spec);
	return j;
}

static void expect_error(const char *body, const char *code, const char *path, const char *name)
{
	api_job_spec spec;
	api_error err;
	memset(&err, 0, sizeof err);
	memset(&spec, 0, sizeof spec);
	int rc = api_job_prepare(body, strlen(body), &spec, &err);
	CHECK(rc != 0 && err.http_status == 422 && strcmp(err.code, code) == 0 && strcmp(err.path, path) == 0,
	      "%s: 422 %s at %s (got %d %s at \"%s\": %s)", name, code, path, err.http_status, err.code, err.path,
	      err.message);
	if (rc == 0)
		api_job_spec_free(&spec);
}

static double num(const json_t *o, const char *key)
{
	return json_number_value(json_object_get(o, key));
}

/* Every crossing of the closed form below rpm_to against the result's, one to one: the same
 * count per order and direction (none missed, none extra) and each rpm within 2e-6 (the api
 * bisects to 1e-6, CRIT_RTOL; the shaft is exact in both, so that bisection is the error). Forward and backward differ by about 1e-5 here,
 * so a label swapped between them fails. */
static void check_against_closed_form(const json_t *w, double P, const int *orders, int no, double rpm_to,
				      const char *name)
{
	shaft s = the_shaft();
	const json_t *cs = json_object_get(w, "critical_speeds");
	int want_total = 0;
	for (int oi = 0; oi < no; oi++)
		for (int sig = 1; sig >= -1; sig -= 2) {
			int got_n = 0;
			for (size_t j = 0; j < json_array_size(cs); j++) {
				const json_t *c = json_array_get(cs, j);
				const char *wh = json_string_value(json_object_get(c, "whirl"));
				if (json_integer_value(json_object_get(c, "order")) == orders[oi] && wh &&
				    strcmp(wh, sig > 0 ? "forward" : "backward") == 0)
					got_n++;
			}
			int want_n = 0;
			for (int n = 1; n < 40; n++) {
				double r = critical_rpm(&s, n, orders[oi], sig, P);
				if (!(r <= rpm_to))
					break;
				want_n++;
				/* the n-th crossing of this order and direction */
				const json_t *hit = NULL;
				for (size_t j = 0; j < json_array_size(cs); j++) {
					const json_t *c = json_array_get(cs, j);
					const char *wh = json_string_value(json_object_get(c, "whirl"));
					if (json_integer_value(json_object_get(c, "order")) == orders[oi] &&
					    json_integer_value(json_object_get(c, "mode")) == n && wh &&
					    strcmp(wh, sig > 0 ? "forward" : "backward") == 0)
						hit = c;
				}
				char nm[200];
				snprintf(nm, sizeof nm, "%s: order %d mode %d %s critical rpm", name, orders[oi], n,
					 sig > 0 ? "forward" : "backward");
				CHECK_REL(hit ? num(hit, "rpm") : NAN, r, 2e-6, nm);
				if (hit)
					CHECK_REL(num(hit, "frequency_hz"), orders[oi] * r / 60.0, 2e-6, nm);
			}
			CHECK(got_n == want_n, "%s: order %d %s: %d crossings below %g rpm (closed form %d)", name,
			      orders[oi], sig > 0 ? "forward" : "backward", got_n, rpm_to, want_n);
			want_total += want_n;
		}
	CHECK((int)json_array_size(cs) == want_total, "%s: %zu crossings in all (closed form %d)", name,
	      json_array_size(cs), want_total);
}

/* The bands are the crossings +- margin merged, the windows their complement in the range. */
static void check_bands(const json_t *w, double from, double to, double margin, const char *name)
{
	const json_t *cs = json_object_get(w, "critical_speeds"), *ab = json_object_get(w, "avoid_bands"),
		     *sw = json_object_get(w, "safe_windows");
	int ok = 1;
	for (size_t j = 0; j < json_array_size(cs); j++) {
		double r = num(json_array_get(cs, j), "rpm"), lo = fmax(from, r * (1 - margin)),
		       hi = fmin(to, r * (1 + margin));
		int inside = 0;
		for (size_t b = 0; b < json_array_size(ab); b++) {
			const json_t *bd = json_array_get(ab, b);
			if (num(bd, "from_rpm") <= lo + 1e-9 && num(bd, "to_rpm") >= hi - 1e-9)
				inside = 1;
		}
		ok &= inside;
		if (j > 0)
			ok &= r >= num(json_array_get(cs, j - 1), "rpm");
	}
	/* bands disjoint and ascending; windows + bands tile [from, to] */
	double covered = 0;
	for (size_t b = 0; b < json_array_size(ab); b++) {
		const json_t *bd = json_array_get(ab, b);
		covered += num(bd, "to_rpm") - num(bd, "from_rpm");
		if (b > 0)
			ok &= num(bd, "from_rpm") > num(json_array_get(ab, b - 1), "to_rpm");
	}
	for (size_t i = 0; i < json_array_size(sw); i++) {
		const json_t *win = json_array_get(sw, i);
		double a = num(win, "from_rpm"), b = num(win, "to_rpm");
		covered += b - a;
		for (size_t j = 0; j < json_array_size(cs); j++) {
			double r = num(json_array_get(cs, j), "rpm");
			ok &= !(r * (1 + margin) > a + 1e-9 && r * (1 - margin) < b - 1e-9);
		}
	}
	CHECK(ok && fabs(covered - (to - from)) < 1e-6 * to,
	      "%s: avoid bands hold every crossing +- %g, disjoint; safe windows touch none; together %.9g of %g "
	      "rpm",
	      name, margin, covered, to - from);
}

static void test_shaft(void)
{
	int orders[] = {1, 3};
	char *body = request("critical_speeds", "{\"from\":0,\"to\":500,\"points\":41,\"wob\":[\"50 kN\",0],"
						"\"orders\":[3,1,3],\"margin\":0.08,\"axial_load\":\"uniform\","
						"\"modes\":4}");
	char *csv = NULL;
	json_t *r = run(body, "critical_speeds shaft", &csv);
	free(body);
	if (!r)
		return;
	const json_t *wobs = json_object_get(r, "wobs");
	CHECK(json_array_size(wobs) == 2 && num(json_array_get(wobs, 0), "wob_n") == 0 &&
		  num(json_array_get(wobs, 1), "wob_n") == 50000,
	      "WOBs sorted ascending in SI");
	const json_t *ord = json_object_get(r, "orders");
	CHECK(json_array_size(ord) == 2 && json_integer_value(json_array_get(ord, 0)) == 1 &&
		  json_integer_value(json_array_get(ord, 1)) == 3,
	      "orders sorted and unique");
	for (size_t i = 0; i < json_array_size(wobs); i++) {
		const json_t *w = json_array_get(wobs, i);
		char nm[64];
		snprintf(nm, sizeof nm, "shaft at WOB %g N", num(w, "wob_n"));
		CHECK(!json_is_true(json_object_get(w, "buckled")), "%s: not buckled (Euler load 190 kN)", nm);
		check_against_closed_form(w, num(w, "wob_n"), orders, 2, 500, nm);
		check_bands(w, 0, 500, 0.08, nm);
		const json_t *cv = json_object_get(w, "curves");
		int planar = 0;
		for (size_t j = 0; j < json_array_size(cv); j++)
			planar |= strcmp(json_string_value(json_object_get(json_array_get(cv, j), "whirl")), "planar") == 0;
		CHECK(json_array_size(cv) >= 4 && !planar, "%s: %zu Campbell curves, each forward or backward", nm,
		      json_array_size(cv));
	}
	/* compression lowers the critical speeds */
	double f0 = num(json_array_get(wobs, 0), "first_critical_rpm"),
	       f1 = num(json_array_get(wobs, 1), "first_critical_rpm");
	CHECK(f1 < f0 && num(r, "first_critical_rpm") == f1, "first critical rpm: %g at 50 kN < %g at 0 N, overall %g",
	      f1, f0, num(r, "first_critical_rpm"));
	CHECK((int)num(r, "safe_windows") == (int)json_array_size(json_object_get(r, "safe_at_all_wobs")) &&
		  num(r, "widest_safe_window_rpm") > 0,
	      "headlines: %g safe windows at every WOB, widest %g rpm", num(r, "safe_windows"),
	      num(r, "widest_safe_window_rpm"));
	static const char hdr[] = "wob_n,mode,whirl,order,rpm,frequency_hz,band_from_rpm,band_to_rpm\n";
	CHECK(csv && strncmp(csv, hdr, strlen(hdr)) == 0, "CSV header");
	size_t rows = 0;
	for (const char *c = csv; c && *c; c++)
		rows += *c == '\n';
	size_t want = 1;
	for (size_t i = 0; i < json_array_size(wobs); i++)
		want += json_array_size(json_object_get(json_array_get(wobs, i), "critical_speeds"));
	CHECK(rows == want, "CSV: one row per critical speed (%zu lines, want %zu)", rows, want);
	free(csv);
	json_decref(r);
}

/* Buckled WOB: no crossing, the whole range to avoid. */
static void test_buckled(void)
{
	char *body = request("critical_speeds", "{\"to\":\"300 rpm\",\"wob_range\":{\"from\":\"100 kN\","
						"\"to\":\"250 kN\",\"points\":2},\"axial_load\":\"uniform\",\"modes\":2}");
	json_t *r = run(body, "critical_speeds buckled", NULL);
	free(body);
	if (!r)
		return;
	const json_t *w = json_array_get(json_object_get(r, "wobs"), 1);
	const json_t *ab = json_object_get(w, "avoid_bands");
	CHECK(json_is_true(json_object_get(w, "buckled")) && json_array_size(json_object_get(w, "critical_speeds")) == 0 &&
		  json_array_size(ab) == 1 && num(json_array_get(ab, 0), "to_rpm") == 300 &&
		  json_array_size(json_object_get(w, "safe_windows")) == 0,
	      "250 kN (above the 190 kN Euler load): buckled, the whole range avoided");
	CHECK(json_array_size(json_object_get(r, "safe_at_all_wobs")) == 0 && num(r, "safe_windows") == 0,
	      "no rpm safe at every WOB");
	json_decref(r);
}

/* campbell.lateral carries the same critical speeds at its WOB. */
static void test_campbell(void)
{
	int orders[] = {1};
	char *body = request("campbell.lateral", "{\"sweep\":\"rpm\",\"from\":0,\"to\":400,\"points\":21,"
						 "\"wob\":\"50 kN\",\"axial_load\":\"uniform\",\"modes\":4}");
	json_t *r = run(body, "campbell.lateral with critical speeds", NULL);
	free(body);
	if (!r)
		return;
	check_against_closed_form(r, 50000, orders, 1, 400, "campbell.lateral");
	check_bands(r, 0, 400, 0.1, "campbell.lateral");
	json_decref(r);
	body = request("campbell.lateral", "{\"sweep\":\"wob\",\"from\":0,\"to\":\"50 kN\",\"points\":3,"
					   "\"rpm\":120,\"axial_load\":\"uniform\",\"modes\":4}");
	r = run(body, "campbell.lateral WOB sweep at 120 rpm", NULL);
	free(body);
	const json_t *cv = json_object_get(r, "curves");
	int planar = 0, fw = 0, bw = 0;
	for (size_t j = 0; j < json_array_size(cv); j++) {
		const char *wh = json_string_value(json_object_get(json_array_get(cv, j), "whirl"));
		planar |= wh && strcmp(wh, "planar") == 0;
		fw |= wh && strcmp(wh, "forward") == 0;
		bw |= wh && strcmp(wh, "backward") == 0;
	}
	CHECK(r && !planar && fw && bw, "WOB sweep at 120 rpm: split pairs labelled forward and backward, none planar");
	json_decref(r);
}

static void test_errors(void)
{
	char *b;
	expect_error(b = request("critical_speeds", "{\"from\":100}"), "missing_field", "params.to", "to required");
	free(b);
	expect_error(b = request("critical_speeds", "{\"from\":300,\"to\":200}"), "invalid_value", "params.to",
		     "to above from");
	free(b);
	expect_error(b = request("critical_speeds", "{\"to\":200,\"orders\":[1,0]}"), "invalid_value",
		     "params.orders[1]", "order 0");
	free(b);
	expect_error(b = request("critical_speeds", "{\"to\":200,\"orders\":[]}"), "invalid_value", "params.orders",
		     "empty orders");
	free(b);
	expect_error(b = request("critical_speeds", "{\"to\":200,\"wob\":[\"10 kN\",\"3 m\"]}"), "wrong_dimension",
		     "params.wob[1]", "a WOB of the wrong dimension");
	free(b);
	expect_error(b = request("critical_speeds", "{\"to\":200,\"wob\":[1],\"wob_range\":{\"from\":0,\"to\":1}}"),
		     "invalid_value", "params.wob_range", "wob and wob_range");
	free(b);
	expect_error(b = request("critical_speeds", "{\"to\":200,\"margin\":0.9}"), "invalid_value", "params.margin",
		     "margin 0.9");
	free(b);
	expect_error(b = request("critical_speeds", "{\"to\":200,\"rpm\":3}"), "unknown_field", "params.rpm",
		     "unknown key");
	free(b);
}

int main(void)
{
	test_shaft();
	test_buckled();
	test_campbell();
	test_errors();
	return check_done();
}
