/* tests/api/test_lateral_api.c: kinds modal.lateral, campbell.lateral and buckling end to end
 * through api/api.h (api_job_prepare + api_job_run): the binding result fields against closed
 * forms of a pinned-pinned rotating Timoshenko shaft, the thesis Table 4.1 BHA (Table 4.2 and
 * its mud modes), and the 422 errors with their paths and reasons. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "api.h"
#include "check.h"
#include "engine/lat_fem.h"

/* ---- the closed form ---------------------------------------------------------------------
 * A uniform pinned-pinned Timoshenko shaft of length L under a uniform compression P,
 * spinning at S (rad/s), whirling at Omega (signed: > 0 forward). In the energy functional
 * of engine/lateral.h, w = W sin(k x), psi = Psi cos(k x), k = n pi / L satisfy both ends
 * (w = 0, moment EI psi' = 0) and decouple per n into the 2x2 system
 *   [ks k^2 - P k^2 - m Om^2,  -ks k         ] [W  ]
 *   [-ks k,   EI k^2 + ks - rhoI (Om^2 - 2 S Om)] [Psi] = 0,
 * whose determinant vanishes at the whirl frequencies (at Om = 0: Engesser's P = PE/(1 +
 * PE/ks)). Written here from the functional, independently of the engine's element. */
typedef struct {
	double L, ei, ks, m, rot;
} shaft;

static double shaft_det(const shaft *s, int n, double P, double spin, double om)
{
	double k = n * M_PI / s->L;
	double a = s->ks * k * k - P * k * k - s->m * om * om;
	double d = s->ei * k * k + s->ks - s->rot * (om * om - 2 * spin * om);
	return a * d - s->ks * s->ks * k * k;
}

/* The lowest root |Om| (rad/s) of mode n in direction dir (+1, -1): the determinant is
 * positive at Om = 0 below buckling and falls through zero at the bending branch; scanned in
 * steps of 0.2 % and bisected to machine precision. */
static double shaft_freq(const shaft *s, int n, int dir, double P, double spin)
{
	double k = n * M_PI / s->L;
	double guess = k * k * sqrt(s->ei / s->m); /* Euler-Bernoulli estimate */
	double a = 0, fa = shaft_det(s, n, P, spin, 0);
	for (int i = 1; i < 20000; i++) {
		double b = guess * 0.002 * i, fb = shaft_det(s, n, P, spin, dir * b);
		if ((fa > 0) != (fb > 0)) {
			for (int it = 0; it < 200 && b - a > 1e-15 * b; it++) {
				double c = 0.5 * (a + b), fc = shaft_det(s, n, P, spin, dir * c);
				if ((fc > 0) == (fa > 0)) {
					a = c;
					fa = fc;
				} else {
					b = c;
				}
			}
			return 0.5 * (a + b);
		}
		a = b;
		fa = fb;
	}
	return NAN;
}

/* The shaft of these tests: 4.1 m of 11 in x 2.8125 in collar, stubby and heavy so that the
 * gyroscopic split of forward and backward whirl (0.9 % at 3000 rpm) is far above the tolerances. */
#define SH_L  4.1
#define SH_DO 0.2794
#define SH_DI 0.0714375
static shaft the_shaft(void)
{
	double ro = SH_DO / 2, ri = SH_DI / 2, A = M_PI * (ro * ro - ri * ri);
	double In = M_PI / 4 * (pow(ro, 4) - pow(ri, 4));
	shaft s = {SH_L, 210e9 * In, 0.5 * 81e9 * A, 7800 * A, 7800 * In};
	return s;
}

static char *shaft_request(const char *kind, const char *params)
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

/* ---- helpers ----------------------------------------------------------------------------- */
static json_t *load_case(const char *file)
{
	const char *cd = getenv("DRILLDYN_CASES");
	char path[1024];
	snprintf(path, sizeof path, "%s/%s", cd ? cd : DRILLDYN_TEST_CASES, file);
	json_t *c = json_load_file(path, 0, NULL);
	CHECK(c != NULL, "case %s loads (set DRILLDYN_CASES)", path);
	return c;
}

/* prepare + run a body; the parsed result (new reference) or NULL (reported). */
static json_t *run_body(const char *body, const char *name)
{
	api_job_spec spec;
	api_error err;
	char *res = NULL;
	json_t *j = NULL;
	memset(&err, 0, sizeof err);
	if (!body || api_job_prepare(body, strlen(body), &spec, &err) != 0) {
		CHECK(0, "%s: prepared (%s at %s: %s)", name, err.code, err.path, err.message);
		return NULL;
	}
	double t0 = eng_now();
	int rc = api_job_run(spec.canonical, "/nonexistent", NULL, &res, &err);
	double dt = eng_now() - t0;
	CHECK(rc == 0 && res, "%s: runs in %.3f s (estimated %.3f s) %s", name, dt, spec.cost,
	      rc ? err.message : "");
	if (res)
		j = json_loads(res, JSON_REJECT_DUPLICATES, NULL);
	free(res);
	api_job_spec_free(&spec);
	return j;
}

static json_t *run_json(const json_t *req, const char *name)
{
	char *body = json_dumps(req, JSON_COMPACT);
	json_t *r = run_body(body, name);
	free(body);
	return r;
}

/* The request must fail with 422 invalid_value at path, the message containing `reason`,
 * either at prepare (at_run 0) or, having been accepted, at run (at_run 1). */
static void expect_422(const char *body, int at_run, const char *path, const char *reason, const char *name)
{
	api_job_spec spec;
	api_error err;
	char *res = NULL;
	memset(&err, 0, sizeof err);
	memset(&spec, 0, sizeof spec);
	int rc = body ? api_job_prepare(body, strlen(body), &spec, &err) : -2;
	int stage_ok = at_run ? rc == 0 : rc == -1;
	if (at_run && rc == 0) {
		rc = api_job_run(spec.canonical, "/nonexistent", NULL, &res, &err);
		stage_ok = rc == -1 && !res;
	}
	CHECK(stage_ok && err.http_status == 422 && strcmp(err.code, "invalid_value") == 0 &&
		  strcmp(err.path, path) == 0 && strstr(err.message, reason) != NULL,
	      "%s: 422 invalid_value at %s%s (got %d %s at \"%s\": %s)", name, path,
	      at_run ? " when run" : "", err.http_status, err.code, err.path, err.message);
	free(res);
	api_job_spec_free(&spec);
}

static double num(const json_t *o, const char *key)
{
	const json_t *v = json_object_get(o, key);
	return json_is_number(v) ? json_number_value(v) : NAN;
}

static double at(const json_t *arr, size_t i)
{
	const json_t *v = json_array_get(arr, i);
	return json_is_number(v) ? json_number_value(v) : NAN;
}

/* max_i |value_i - s sin(n pi x_i / L)|, s scaling the sine to the shape's peak sample, which
 * must be +-1 (INFINITY otherwise); the sample count and last position are returned. */
static double sin_shape_error(const json_t *shape, int n, double L, int *npts, double *x_last)
{
	const json_t *x = json_object_get(shape, "at_m"), *v = json_object_get(shape, "value");
	size_t np = json_array_size(v), ip = 0;
	*npts = json_array_size(x) == np ? (int)np : -1;
	*x_last = at(x, np ? np - 1 : 0);
	for (size_t i = 0; i < np; i++)
		if (fabs(at(v, i)) > fabs(at(v, ip)))
			ip = i;
	/* the peak sample is +-1 (several peaks of equal height may share it); scale the sine
	 * by the value there */
	double sp = sin(n * M_PI * at(x, ip) / L), scale = at(v, ip) / sp, err = np ? 0 : INFINITY;
	for (size_t i = 0; i < np; i++)
		err = fmax(err, fabs(at(v, i) - scale * sin(n * M_PI * at(x, i) / L)));
	return fabs(fabs(at(v, ip)) - 1) > 1e-12 ? INFINITY : err;
}

/* The result's CSV table: its header line and the number of data rows. */
static int csv_of(const char *kind, const json_t *r, char *header, size_t hlen)
{
	char *txt = json_dumps(r, JSON_COMPACT), *csv = NULL;
	api_error err;
	int rows = -1;
	header[0] = 0;
	if (txt && api_result_csv(kind, txt, &csv, &err) == 0 && csv) {
		const char *nl = strchr(csv, '\n');
		size_t n = nl ? (size_t)(nl - csv) : strlen(csv);
		snprintf(header, hlen, "%.*s", (int)n, csv);
		rows = 0;
		for (const char *q = nl; q && *q; q++)
			rows += *q == '\n';
		rows -= 1; /* the header's own newline */
	}
	free(txt);
	free(csv);
	return rows;
}

/* ---- the shaft through the three kinds ---------------------------------------------------- */

static void test_shaft_modal(void)
{
	shaft s = the_shaft();
	char *body = shaft_request("modal.lateral", "{\"modes\":4,\"shape_points\":201,\"wob\":\"30 klbf\",\"axial_load\":\"uniform\"}");
	json_t *r = run_body(body, "modal.lateral pinned-pinned shaft under 30 klbf");
	free(body);
	if (!r)
		return;
	double P = 30000 * 4.4482216152605; /* klbf, exact by definition of the lbf */
	const json_t *modes = json_object_get(r, "modes");
	CHECK(json_array_size(modes) == 4, "shaft: 4 modes (got %zu)", json_array_size(modes));
	for (size_t i = 0; i < json_array_size(modes); i++) {
		const json_t *md = json_array_get(modes, i);
		int n = (int)i + 1;
		double om = shaft_freq(&s, n, 1, P, 0), k = n * M_PI / SH_L;
		char name[96];
		CHECK(json_integer_value(json_object_get(md, "index")) == n, "shaft mode %d: index", n);
		snprintf(name, sizeof name, "shaft mode %d frequency_hz vs closed form", n);
		/* engine roots to 1e-10, 12 printed digits, closed form to 1e-15: 1e-8 */
		CHECK_REL(num(md, "frequency_hz"), om / (2 * M_PI), 1e-8, name);
		/* eq. 2.14a: int m w^2 + rhoI psi^2 with W = 1/max_i |sin| (the peak sample is
		 * normalised to 1) and Psi from the second row of the 2x2 system */
		int npts;
		double xl, err = sin_shape_error(json_object_get(md, "shape"), n, SH_L, &npts, &xl);
		const json_t *v = json_object_get(json_object_get(md, "shape"), "value");
		const json_t *x = json_object_get(json_object_get(md, "shape"), "at_m");
		double smax = 0;
		for (size_t q = 0; q < json_array_size(x); q++)
			smax = fmax(smax, fabs(sin(k * at(x, q))));
		double W = 1 / smax, Psi = s.ks * k * W / (s.ei * k * k + s.ks - s.rot * om * om);
		double M = 0.5 * SH_L * (s.m * W * W + s.rot * Psi * Psi);
		snprintf(name, sizeof name, "shaft mode %d modal_mass vs closed form", n);
		/* the shape is exact up to the root (1e-10): 1e-8 */
		CHECK_REL(num(md, "modal_mass"), M, 1e-8, name);
		snprintf(name, sizeof name, "shaft mode %d modal_stiffness = w^2 M", n);
		CHECK_REL(num(md, "modal_stiffness"), om * om * M, 1e-8, name);
		CHECK(npts == 201 && at(x, 0) == 0 && fabs(xl - SH_L) < 1e-12 && err < 1e-7 &&
			  json_array_size(v) == 201,
		      "shaft mode %d shape: 201 points from 0 to L, sin(%d pi x/L) (%.1e)", n, n, err);
	}
	char hdr[256];
	int rows = csv_of("modal.lateral", r, hdr, sizeof hdr);
	CHECK(rows == 4 && strcmp(hdr, "index,frequency_hz,whirl,modal_mass,modal_stiffness") == 0,
	      "modal.lateral csv: header and 4 rows (got %d, \"%s\")", rows, hdr);
	json_decref(r);
}

static void test_shaft_buckling(void)
{
	shaft s = the_shaft();
	char *body =
	    shaft_request("buckling", "{\"loads\":4,\"axial_load\":\"uniform\",\"shape_points\":65}");
	json_t *r = run_body(body, "buckling pinned-pinned shaft");
	free(body);
	if (!r)
		return;
	const json_t *cl = json_object_get(r, "critical_loads");
	CHECK(json_array_size(cl) == 4, "buckling: 4 critical loads (got %zu)", json_array_size(cl));
	for (size_t i = 0; i < json_array_size(cl); i++) {
		const json_t *b = json_array_get(cl, i);
		int n = (int)i + 1, npts;
		double k = n * M_PI / SH_L, PE = s.ei * k * k, xl;
		char name[96];
		CHECK(json_integer_value(json_object_get(b, "index")) == n, "buckling load %d: index", n);
		snprintf(name, sizeof name, "buckling load_n %d vs Engesser PE/(1+PE/kGA)", n);
		/* roots to 1e-10 (default rtol), 12 printed digits: 1e-8 */
		CHECK_REL(num(b, "load_n"), PE / (1 + PE / s.ks), 1e-8, name);
		double err = sin_shape_error(json_object_get(b, "shape"), n, SH_L, &npts, &xl);
		CHECK(npts == 65 && fabs(xl - SH_L) < 1e-12 && err < 1e-7,
		      "buckling load %d shape: 65 points to L, sin(%d pi x/L) (%.1e)", n, n, err);
	}
	char hdr[256];
	int rows = csv_of("buckling", r, hdr, sizeof hdr);
	CHECK(rows == 4 && strcmp(hdr, "index,load_n,top_length_m") == 0,
	      "buckling csv: header and 4 rows (got %d, \"%s\")", rows, hdr);
	json_decref(r);
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return (x > y) - (x < y);
}

/* The (n, whirl) of frequency fh (Hz) at spin: the closed-form mode nearest to it. */
static int shaft_which(const shaft *s, int dir, double spin, double fh, double *rel)
{
	int best_n = 0;
	*rel = INFINITY;
	for (int n = 1; n <= 12; n++) {
		double e = fabs(fh / (shaft_freq(s, n, dir, 0, spin) / (2 * M_PI)) - 1);
		if (e < *rel) {
			*rel = e;
			best_n = n;
		}
	}
	return best_n;
}

static void test_shaft_campbell_rpm(void)
{
	shaft s = the_shaft();
	enum { NPT = 7, NMODE = 6 };
	char *body = shaft_request("campbell.lateral", "{\"sweep\":\"rpm\",\"from\":0,\"to\":\"50 Hz\","
						       "\"points\":7,\"modes\":6,\"axial_load\":\"uniform\"}");
	json_t *r = run_body(body, "campbell.lateral rpm sweep of the shaft");
	free(body);
	if (!r)
		return;
	const json_t *curves = json_object_get(r, "curves");
	size_t nc = json_array_size(curves);
	/* each curve is one (n, whirl): its first point names n, and every point of the curve is
	 * that n's closed-form frequency at its speed; at each speed the six computed are the six
	 * lowest of the closed form (both directions), so none is missed */
	int fields = nc >= 6, tracked = nc >= 6, lowest = 1;
	double split = 0;
	double worst = 0;
	for (size_t c = 0; c < nc; c++) {
		const json_t *cv = json_array_get(curves, c);
		const json_t *f = json_object_get(cv, "frequency_hz"), *x = json_object_get(cv, "rpm");
		const char *w = json_string_value(json_object_get(cv, "whirl"));
		int dir = w && strcmp(w, "backward") == 0 ? -1 : 1, n = 0;
		fields &= json_integer_value(json_object_get(cv, "mode")) == (json_int_t)c + 1 &&
			  json_array_size(f) == NPT && json_array_size(x) == NPT &&
			  !json_object_get(cv, "wob_n") && w &&
			  (strcmp(w, "forward") == 0 || strcmp(w, "backward") == 0);
		for (int p = 0; p < NPT; p++) {
			double rpm = 3000.0 * p / (NPT - 1), spin = rpm * M_PI / 30, rel;
			fields &= fabs(at(x, (size_t)p) - rpm) <= 1e-9 * (1 + rpm);
			if (!json_is_number(json_array_get(f, (size_t)p)))
				continue;
			double fh = at(f, (size_t)p);
			if (!n)
				n = shaft_which(&s, dir, spin, fh, &rel);
			rel = fabs(fh / (shaft_freq(&s, n, dir, 0, spin) / (2 * M_PI)) - 1);
			worst = fmax(worst, rel);
			/* roots to 1e-10, 12 printed digits: 1e-8 */
			tracked &= rel < 1e-8;
		}
	}
	for (int p = 0; p < NPT; p++) {
		double spin = 3000.0 * p / (NPT - 1) * M_PI / 30, cf[2 * NMODE], got[64];
		int ng = 0;
		for (int n = 1; n <= NMODE; n++)
			for (int d = 0; d < 2; d++)
				cf[2 * (n - 1) + d] = shaft_freq(&s, n, d ? -1 : 1, 0, spin) / (2 * M_PI);
		qsort(cf, 2 * NMODE, sizeof(double), cmp_double);
		for (size_t c = 0; c < nc; c++) {
			const json_t *v = json_array_get(
			    json_object_get(json_array_get(curves, c), "frequency_hz"), (size_t)p);
			if (json_is_number(v) && ng < 64)
				got[ng++] = json_number_value(v);
		}
		qsort(got, (size_t)ng, sizeof(double), cmp_double);
		lowest &= ng == NMODE;
		for (int q = 0; q < ng && q < NMODE; q++)
			lowest &= fabs(got[q] / cf[q] - 1) < 1e-8;
		if (p == NPT - 1)
			split = cf[1] / cf[0] - 1;
	}
	CHECK(fields, "campbell rpm: %zu curves, mode 1.., whirl, rpm[] 0..3000, frequency_hz[] of 7", nc);
	CHECK(tracked,
	      "campbell rpm: each curve is one (n, whirl) of the closed form at every speed "
	      "(worst %.1e, tol 1e-8)",
	      worst);
	CHECK(lowest, "campbell rpm: at each speed the 6 lowest closed-form frequencies, none missed");
	/* the direction check means something: the split is 4 orders above its tolerance */
	CHECK(split > 1e-4, "campbell rpm: forward and backward mode 1 split by %.2e at 3000 rpm", split);
	char hdr[512];
	int rows = csv_of("campbell.lateral", r, hdr, sizeof hdr);
	CHECK(rows == NPT && strncmp(hdr, "rpm,mode_1_", 11) == 0 && strstr(hdr, "_backward_hz") &&
		  strstr(hdr, "_forward_hz"),
	      "campbell.lateral csv: rpm column, a column per curve, 7 rows (got %d, \"%s\")", rows, hdr);
	json_decref(r);
}

static void test_shaft_campbell_wob(void)
{
	shaft s = the_shaft();
	double k = M_PI / SH_L, PE = s.ei * k * k, P1 = PE / (1 + PE / s.ks);
	char params[256];
	snprintf(params, sizeof params,
		 "{\"sweep\":\"wob\",\"from\":0,\"to\":%.17g,\"points\":5,\"modes\":3,\"axial_load\":\"uniform\"}", 0.9 * P1);
	char *body = shaft_request("campbell.lateral", params);
	json_t *r = run_body(body, "campbell.lateral WOB sweep of the shaft to 0.9 P1");
	free(body);
	if (!r)
		return;
	const json_t *curves = json_object_get(r, "curves");
	int ok = json_array_size(curves) == 3;
	double worst = 0;
	/* at 0 rpm and distinct frequencies each curve is one n, in order */
	for (size_t c = 0; ok && c < 3; c++) {
		const json_t *cv = json_array_get(curves, c);
		ok &= json_integer_value(json_object_get(cv, "mode")) == (json_int_t)c + 1 &&
		      json_array_size(json_object_get(cv, "wob_n")) == 5 && !json_object_get(cv, "rpm");
		for (size_t p = 0; ok && p < 5; p++) {
			double P = 0.9 * P1 * (double)p / 4;
			double want = shaft_freq(&s, (int)c + 1, 1, P, 0) / (2 * M_PI);
			ok &= fabs(at(json_object_get(cv, "wob_n"), p) - P) <= 1e-9 * P1;
			worst = fmax(worst, fabs(at(json_object_get(cv, "frequency_hz"), p) / want - 1));
		}
	}
	CHECK(ok && worst < 1e-8, "campbell wob: 3 curves, wob_n[] of 5, closed form (worst %.1e)", worst);
	/* the first frequency falls as sqrt(1 - P/P1) for the shear-free column: here it must at
	 * least fall below 40 % of its unloaded value at 0.9 P1 */
	const json_t *f1 = json_object_get(json_array_get(curves, 0), "frequency_hz");
	CHECK(at(f1, 4) < 0.4 * at(f1, 0), "campbell wob: mode 1 softens toward buckling");
	json_decref(r);
}

/* ---- the thesis case (Table 4.1) ---------------------------------------------------------- */

/* Independent reference: the Table 4.1 BHA as a Timoshenko FEM (tests/engine/lat_fem.h)
 * with section properties written here: EI, kGA (kappa 0.5, G 81 GPa), m = rho A plus the
 * mud added mass rho_mud (Cm Ao + Ai) of eq. 4.12, rho I; the four 1e6 N/m stabilizers at
 * the junctions (mesh nodes), clamped top, free bit, a uniform compression P. Two meshes
 * (h = 1/4 and 1/8 m) and Richardson's h^2 extrapolation: against the 1/8-1/16 m pair its
 * residual is up to 6e-6 (mode 1 under the WOB), hence the 2e-5 below. */
static int table41_fem(double rho_mud, double P, int nev, double *f_hz)
{
	static const double len[5] = {3.81, 19.812, 10.67, 10.67, 6.238};
	static const double od[5] = {0.17145, 0.17145, 0.17145, 0.2032, 0.2032};
	double w1[12], w2[12];
	int st = 0;
	for (int mesh = 0; mesh < 2; mesh++) {
		fem_chain c;
		memset(&c, 0, sizeof c);
		c.nseg = 5;
		for (int i = 0; i < 5; i++) {
			double ro = od[i] / 2, ri = 0.142876 / 2, Ao = M_PI * ro * ro, Ai = M_PI * ri * ri;
			double In = M_PI / 4 * (pow(ro, 4) - pow(ri, 4));
			c.seg[i] = (fem_beam){len[i],
					      210e9 * In,
					      0.5 * 81e9 * (Ao - Ai),
					      7800 * (Ao - Ai) + rho_mud * (1.0 * Ao + Ai),
					      7800 * In,
					      0,
					      0,
					      0,
					      1};
			c.nel[i] = (int)ceil(len[i] * (mesh ? 8 : 4));
		}
		c.wob = P;
		static const double stab[4] = {3.81, 23.622, 34.292, 44.962};
		for (int k = 0; k < 4; k++) {
			c.spr_at[k] = stab[k];
			c.spr_k[k] = 1e6;
		}
		c.nspr = 4;
		c.top_fix = 3u;
		c.bit_fix = 0u;
		st |= fem_chain_frequencies(&c, nev, mesh ? w2 : w1);
	}
	for (int k = 0; k < nev; k++)
		f_hz[k] = (4 * w2[k] - w1[k]) / 3 / (2 * M_PI);
	return st;
}

static void test_table_4_1(void)
{
	json_t *c = load_case("lateral-bha-table-4-1.json");
	if (!c)
		return;
	const json_t *req = json_object_get(c, "request"), *ex = json_object_get(c, "expected");
	json_t *r = run_json(req, "Table 4.1 BHA, no mud, no WOB");
	const json_t *row = json_object_get(ex, "no_wob_no_mud");
	const json_t *want = json_object_get(row, "thesis");
	double tol = num(row, "relative_tolerance");
	if (r) {
		const json_t *modes = json_object_get(r, "modes");
		CHECK(json_array_size(modes) == 6 && tol == 0.005, "Table 4.2: 6 modes (got %zu), tol 0.5 %%",
		      json_array_size(modes));
		for (size_t i = 0; i < 6 && i < json_array_size(modes); i++) {
			const json_t *md = json_array_get(modes, i);
			char name[96];
			snprintf(name, sizeof name, "Table 4.2 first row (xi = 0) mode %zu", i + 1);
			CHECK_REL(num(md, "frequency_hz"), at(want, i), 0.005, name);
			double w = 2 * M_PI * num(md, "frequency_hz");
			const json_t *sh = json_object_get(md, "shape");
			const json_t *v = json_object_get(sh, "value");
			double vmax = 0;
			for (size_t q = 0; q < json_array_size(v); q++)
				vmax = fmax(vmax, fabs(at(v, q)));
			CHECK(json_integer_value(json_object_get(md, "index")) == (json_int_t)i + 1 &&
				  num(md, "modal_mass") > 0 &&
				  fabs(num(md, "modal_stiffness") - w * w * num(md, "modal_mass")) <=
				      1e-9 * num(md, "modal_stiffness") &&
				  json_array_size(json_object_get(sh, "at_m")) == 201 &&
				  fabs(at(json_object_get(sh, "at_m"), 200) - 51.2) < 1e-9 &&
				  vmax <= 1 + 1e-12 && vmax > 0.99 && at(v, 0) == 0,
			      /* normalised by the exact peak, which may lie between samples (201
			       * points of a mode of at most 6 half waves: within cos(6 pi / 400)) */
			      "Table 4.1 mode %zu: index, K = w^2 M > 0, 201 samples to 51.2 m, clamped top, "
			      "max |value| ~1",
			      i + 1);
		}
		json_decref(r);
	}
	/* water: five modes below 4.1 Hz (the thesis' search printed four), against the case's
	 * Euler-Bernoulli fine-mesh FEM (4 digits; shear and rotary inertia, which the engine
	 * keeps, lower these modes by up to 0.2 %): 0.5 %; and against the Timoshenko FEM above,
	 * Richardson-extrapolated: 2e-5 */
	json_t *mreq = json_deep_copy(req);
	const json_t *mud = json_object_get(json_object_get(ex, "mud_water"), "model.mud");
	json_object_set(json_object_get(mreq, "model"), "mud", (json_t *)mud);
	json_object_set_new(json_object_get(mreq, "params"), "modes", json_integer(10));
	json_object_set_new(json_object_get(mreq, "params"), "max_frequency", json_string("4.1 Hz"));
	if ((r = run_json(mreq, "Table 4.1 BHA in water below 4.1 Hz"))) {
		const json_t *modes = json_object_get(r, "modes");
		const json_t *fem = json_object_get(json_object_get(ex, "mud_water"), "fine_mesh_fem");
		double ft[6];
		int fst = table41_fem(1000, 0, 6, ft);
		CHECK(json_array_size(modes) == 5 &&
			  json_integer_value(json_object_get(r, "count_below_max")) == 5 &&
			  json_is_false(json_object_get(r, "truncated")),
		      "mud: five modes below 4.1 Hz, none missed (got %zu, count %lld)",
		      json_array_size(modes),
		      (long long)json_integer_value(json_object_get(r, "count_below_max")));
		for (size_t i = 0; i < 5 && i < json_array_size(modes); i++) {
			char name[64];
			snprintf(name, sizeof name, "mud mode %zu vs the case's EB fine-mesh FEM", i + 1);
			CHECK_REL(num(json_array_get(modes, i), "frequency_hz"), at(fem, i), 5e-3, name);
			snprintf(name, sizeof name, "mud mode %zu vs Timoshenko FEM", i + 1);
			CHECK_REL(num(json_array_get(modes, i), "frequency_hz"), fst ? NAN : ft[i], 2e-5,
				  name);
		}
		json_decref(r);
	}
	json_decref(mreq);
	/* 20000 kgf uniform compression: the case's EB fine-mesh FEM (4 digits): 0.5 %, and the
	 * Timoshenko FEM: 2e-5 */
	json_t *wreq = json_deep_copy(req);
	json_object_set_new(json_object_get(wreq, "params"), "wob", json_string("20000 kgf"));
	if ((r = run_json(wreq, "Table 4.1 BHA under 20000 kgf"))) {
		const json_t *modes = json_object_get(r, "modes");
		const json_t *fem =
		    json_object_get(json_object_get(ex, "wob_20000_kgf_uniform"), "fine_mesh_fem");
		double ft[6];
		int fst = table41_fem(0, 20000 * 9.80665, 6, ft);
		CHECK(json_array_size(modes) == 6, "WOB 20000 kgf: 6 modes");
		for (size_t i = 0; i < 6 && i < json_array_size(modes); i++) {
			char name[64];
			snprintf(name, sizeof name, "WOB 20000 kgf mode %zu vs the case's EB FEM", i + 1);
			CHECK_REL(num(json_array_get(modes, i), "frequency_hz"), at(fem, i), 5e-3, name);
			snprintf(name, sizeof name, "WOB 20000 kgf mode %zu vs Timoshenko FEM", i + 1);
			CHECK_REL(num(json_array_get(modes, i), "frequency_hz"), fst ? NAN : ft[i], 2e-5,
				  name);
		}
		json_decref(r);
	}
	json_decref(wreq);

	/* ---- errors on this BHA ---- */
	/* a WOB past the string's first critical load (uniform), found by the buckling kind */
	json_t *breq = json_deep_copy(req);
	json_object_set_new(breq, "kind", json_string("buckling"));
	json_object_set_new(
	    breq, "params",
	    json_pack("{s:i,s:s,s:i}", "loads", 1, "axial_load", "uniform", "shape_points", 5));
	double P1 = NAN;
	if ((r = run_json(breq, "Table 4.1 BHA: first critical load (uniform)"))) {
		P1 = num(json_array_get(json_object_get(r, "critical_loads"), 0), "load_n");
		json_decref(r);
	}
	json_decref(breq);
	CHECK(P1 > 196133 && P1 < 1e7, "Table 4.1 BHA: P1 = %.0f N lies above the 20000 kgf that it carries",
	      P1);
	json_t *q = json_deep_copy(req);
	json_object_set_new(json_object_get(q, "params"), "wob", json_real(1.3 * P1));
	char *body = json_dumps(q, JSON_COMPACT);
	expect_422(body, 1, "params.wob", "buckled", "modal.lateral with WOB = 1.3 P1");
	free(body);
	json_object_set_new(json_object_get(q, "params"), "wob", json_real(0.97 * P1));
	if ((r = run_json(q, "modal.lateral with WOB = 0.97 P1"))) {
		double f1 = num(json_array_get(json_object_get(r, "modes"), 0), "frequency_hz");
		CHECK(f1 > 0 && f1 < 0.5 * at(want, 0), "WOB = 0.97 P1: runs, mode 1 at %.3f Hz (softened)",
		      f1);
		json_decref(r);
	}
	json_object_set_new(q, "kind", json_string("campbell.lateral"));
	json_object_set_new(q, "params",
			    json_pack("{s:s,s:i,s:f,s:i,s:i}", "sweep", "wob", "from", 0, "to", 1.3 * P1,
				      "points", 3, "modes", 2));
	body = json_dumps(q, JSON_COMPACT);
	expect_422(body, 1, "params.to", "buckled", "campbell.lateral WOB sweep past P1");
	free(body);
	json_decref(q);

	/* a stabilizer below the bit (the string is 51.2 m), for each kind */
	static const char *const kinds[3] = {"modal.lateral", "campbell.lateral", "buckling"};
	for (int k = 0; k < 3; k++) {
		q = json_deep_copy(req);
		json_object_set_new(q, "kind", json_string(kinds[k]));
		if (k == 1)
			json_object_set_new(
			    q, "params",
			    json_pack("{s:s,s:i,s:s}", "sweep", "rpm", "from", 0, "to", "120 rpm"));
		if (k == 2)
			json_object_set_new(q, "params", json_object());
		json_t *st = json_array_get(json_object_get(json_object_get(q, "model"), "components"), 2);
		json_object_set_new(st, "at", json_string("60 m"));
		body = json_dumps(q, JSON_COMPACT);
		char name[96];
		snprintf(name, sizeof name, "%s: stabilizer at 60 m outside the 51.2 m string", kinds[k]);
		expect_422(body, 0, "model.components[2].at", "below the bit", name);
		free(body);
		/* a negative stabilizer stiffness */
		json_object_set_new(st, "at", json_string("34.292 m"));
		json_object_set_new(st, "stiffness", json_string("-1e6 N/m"));
		body = json_dumps(q, JSON_COMPACT);
		snprintf(name, sizeof name, "%s: negative stabilizer stiffness", kinds[k]);
		expect_422(body, 0, "model.components[2].stiffness", "stiffness", name);
		free(body);
		json_decref(q);
	}
	/* a radius of curvature below the section's size (0.2032 m collars): modal, Campbell */
	for (int k = 0; k < 2; k++) {
		q = json_deep_copy(req);
		json_object_set_new(q, "kind", json_string(kinds[k]));
		if (k == 1)
			json_object_set_new(
			    q, "params",
			    json_pack("{s:s,s:i,s:s}", "sweep", "wob", "from", 0, "to", "10 kN"));
		json_object_set_new(json_object_get(q, "model"), "curvature",
				    json_pack("{s:s}", "radius", "0.15 m"));
		body = json_dumps(q, JSON_COMPACT);
		char name[96];
		snprintf(name, sizeof name, "%s: curvature radius 0.15 m below the 0.2032 m collar",
			 kinds[k]);
		expect_422(body, 0, "model.curvature.radius", "radius of curvature", name);
		free(body);
		/* and a radius a drilling engineer meets (the thesis' ratio 0.4195 is 33 m) runs */
		json_object_set_new(json_object_get(q, "model"), "curvature",
				    json_pack("{s:s}", "radius", "33 m"));
		snprintf(name, sizeof name, "%s: curvature radius 33 m accepted", kinds[k]);
		if ((r = run_json(q, name)))
			json_decref(r);
		json_decref(q);
	}
	/* a negative spring at the top end */
	q = json_deep_copy(req);
	json_object_set_new(json_object_get(json_object_get(q, "model"), "top"), "lateral",
			    json_pack("{s:{s:s,s:s}}", "boundary", "lateral_stiffness", "-5e5 N/m",
				      "rotational_stiffness", "1e6 N*m/rad"));
	body = json_dumps(q, JSON_COMPACT);
	expect_422(body, 0, "model.top.lateral.boundary.lateral_stiffness", "lateral_stiffness",
		   "modal.lateral: negative top lateral stiffness");
	free(body);
	json_decref(q);
	json_decref(c);
}

int main(void)
{
	test_shaft_modal();
	test_shaft_buckling();
	test_shaft_campbell_rpm();
	test_shaft_campbell_wob();
	test_table_4_1();
	return check_done();
}
