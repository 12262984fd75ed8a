/* tests/api/test_response_api.c: the kinds response.frequency, response.time, shock_absorber and
 * identify.surface through the api (api_job_prepare, api_job_run, api_result_csv): the binding
 * result fields of DESIGN 5.4 checked against closed forms and an independent fine-mesh FEM,
 * the shock-sub case of sec. 3.2.7 (tests/cases/shock-subs-section-3-2-7.json), and every bad
 * input answered with its HTTP status, machine code and the path of the offending field. */
#include <complex.h>
#include <errno.h>
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "api.h"
#include "check.h"
#include "engine/fem_bar.h"

#define IN 0.0254

/* The Table 3.1 string on the Fig. 3.1 hook (tests/cases/axial-string-table-3-1.json), with
 * the distributed damping of sec. 3.2.6 and a surface sensor at 10 m (Fig. 3.1b). */
#define T31_SECTIONS                                                                                         \
	"\"sections\":["                                                                                     \
	"{\"name\":\"s1\",\"length\":\"5 m\",\"outer_diameter\":\"12 in\",\"inner_diameter\":\"2.8 in\"},"   \
	"{\"name\":\"s2\",\"length\":\"5 m\",\"outer_diameter\":\"8 in\",\"inner_diameter\":\"2.8 in\"},"    \
	"{\"name\":\"s3\",\"length\":\"200 m\",\"outer_diameter\":\"5 in\",\"inner_diameter\":\"2.8 in\"},"  \
	"{\"name\":\"s4\",\"length\":\"200 m\",\"outer_diameter\":\"6 in\",\"inner_diameter\":\"2.8 in\"},"  \
	"{\"name\":\"s5\",\"length\":\"50 m\",\"outer_diameter\":\"8 in\",\"inner_diameter\":\"2.8 in\"},"   \
	"{\"name\":\"s6\",\"length\":\"40 m\",\"outer_diameter\":\"9 in\",\"inner_diameter\":\"2.8 in\"},"   \
	"{\"name\":\"s7\",\"length\":\"30 m\",\"outer_diameter\":\"11 in\",\"inner_diameter\":\"2.8 in\"}]"
#define T31_MATERIAL                                                                                         \
	"\"material\":{\"youngs_modulus\":\"210 GPa\",\"shear_modulus\":\"81 GPa\",\"density\":"             \
	"\"7800 kg/m3\",\"poisson_ratio\":0.3}"
#define T31_TOP                                                                                              \
	"\"top\":{\"axial\":{\"mass\":\"23765 kg\",\"stiffness\":\"1e7 N/m\",\"damping\":\"40000 N*s/m\"},"  \
	"\"torsional\":{\"inertia\":\"2000 kg*m2\",\"stiffness\":\"400 N*m/rad\",\"damping\":"               \
	"\"8000 N*m*s/rad\"}}"
#define T31_MODEL                                                                                            \
	"{" T31_MATERIAL "," T31_SECTIONS "," T31_TOP ",\"bit\":{\"axial\":\"free\"},"                       \
	"\"components\":[{\"type\":\"sensor\",\"name\":\"surface\",\"at\":\"10 m\"}],"                       \
	"\"damping\":{\"model\":\"viscous\",\"coefficient\":\"100 N*s/m2\"}}"
/* The same string undamped, for the shock-sub case (its note: the thesis' Fig. 3.8-3.9) */
#define T31_PLAIN "{" T31_MATERIAL "," T31_SECTIONS "," T31_TOP ",\"bit\":{\"axial\":\"free\"}}"

static char updir[] = "/tmp/drilldyn-rspapi-XXXXXX";

/* prepare + run: 0 and *res (caller decrefs), or the stage that failed (1 prepare, 2 run)
 * with *err. */
static int run_req(const char *body, json_t **res, api_error *err)
{
	api_job_spec spec;
	char *out = NULL;
	memset(&spec, 0, sizeof spec);
	memset(err, 0, sizeof *err);
	*res = NULL;
	if (api_job_prepare(body, strlen(body), &spec, err) != 0)
		return 1;
	int rc = api_job_run(spec.canonical, updir, NULL, &out, err);
	api_job_spec_free(&spec);
	if (rc != 0)
		return 2;
	*res = json_loads(out, 0, NULL);
	free(out);
	return *res ? 0 : 2;
}

/* A request that must fail at `stage` with status, code and path. */
static void expect_error(const char *name, int stage, int status, const char *code, const char *path,
			 const char *body)
{
	json_t *res = NULL;
	api_error err;
	int got = run_req(body, &res, &err);
	CHECK(got == stage && err.http_status == status && strcmp(err.code, code) == 0 &&
		  strcmp(err.path, path) == 0,
	      "%s: %s %d %s at %s (got stage %d, %d %s at \"%s\": %s)", name, stage == 1 ? "prepare" : "run",
	      status, code, path, got, err.http_status, err.code, err.path, err.message);
	json_decref(res);
}

static const double *nums(const json_t *a, size_t *n, double *buf, size_t cap)
{
	*n = json_array_size(a);
	if (*n > cap)
		*n = cap;
	for (size_t i = 0; i < *n; i++)
		buf[i] = json_number_value(json_array_get(a, i));
	return buf;
}

/* ---- response.frequency: a uniform bar fixed at the top, forced at its free bit ------------ *
 * u = A sin(kx) satisfies u(0) = 0; EA u'(L) = F gives x_b / F = tan(kL) / (EA k), with
 * k^2 = (rho A w^2 - i w c) / (EA) (DESIGN 3.1), the closed form of the damped bar. */
#define BAR_L  312.5
#define BAR_OD 0.1397 /* 5.5 in */
#define BAR_ID 0.0762 /* 3 in */
#define BAR_C  37.5   /* N s/m2 */

static double complex bar_frf(double f_hz, double c)
{
	double A = M_PI / 4 * (BAR_OD * BAR_OD - BAR_ID * BAR_ID), EA = 210e9 * A, rA = 7800 * A;
	double w = 2 * M_PI * f_hz;
	double complex k = csqrt((rA * w * w - I * w * c) / EA);
	return ctan(k * BAR_L) / (EA * k);
}

static void frequency_tests(void)
{
	char body[4096];
	const char *bar_model = "{\"material\":{\"youngs_modulus\":\"210 GPa\",\"density\":\"7.8 g/cm3\"},"
				"\"sections\":[{\"name\":\"dp\",\"length\":\"312.5 m\",\"outer_diameter\":"
				"\"5.5 in\",\"inner_diameter\":\"3 in\"}],\"top\":{\"axial\":\"fixed\"},"
				"\"damping\":{\"model\":\"viscous\",\"coefficient\":\"37.5 N*s/m2\"}}";
	snprintf(body, sizeof body,
		 "{\"kind\":\"response.frequency\",\"model\":%s,\"params\":{\"input\":{\"at\":\"bit\"},"
		 "\"output\":{\"at\":\"bit\"},\"frequency\":{\"min\":\"0.25 Hz\",\"max\":\"20.25 Hz\","
		 "\"points\":81}}}",
		 bar_model);
	json_t *res = NULL;
	api_error err;
	int rc = run_req(body, &res, &err);
	CHECK(rc == 0, "response.frequency runs (%s %s)", err.code, err.message);
	if (rc == 0) {
		static double f[100], m[100], ph[100];
		size_t nf, nm, np;
		nums(json_object_get(res, "frequency_hz"), &nf, f, 100);
		nums(json_object_get(res, "magnitude"), &nm, m, 100);
		nums(json_object_get(res, "phase_rad"), &np, ph, 100);
		CHECK(nf == 81 && nm == 81 && np == 81,
		      "response.frequency: frequency_hz, magnitude and "
		      "phase_rad have the 81 points (%zu %zu %zu)",
		      nf, nm, np);
		CHECK_REL(f[0], 0.25, 1e-12, "response.frequency: the grid starts at min");
		CHECK_REL(f[80], 20.25, 1e-12, "response.frequency: the grid ends at max");
		/* 1e-6: the DSM of a uniform bar is exact; only the 12-digit canonical rounding of the
		 * inputs and the LU solve's round-off separate it from the closed form */
		double worst = 0, worst_ph = 0;
		for (size_t i = 0; i < nf; i++) {
			double complex h = bar_frf(f[i], BAR_C);
			worst = fmax(worst, fabs(m[i] - cabs(h)) / cabs(h));
			worst_ph = fmax(worst_ph, fabs(remainder(ph[i] - carg(h), 2 * M_PI)));
		}
		CHECK(worst < 1e-6,
		      "response.frequency: |x_b/F| of the damped uniform bar = |tan(kL)/(EA k)| "
		      "within 1e-6 at 81 frequencies (worst %.2e)",
		      worst);
		CHECK(worst_ph < 1e-6, "response.frequency: its phase within 1e-6 rad (worst %.2e)",
		      worst_ph);
		char *txt = json_dumps(res, JSON_COMPACT), *csv = NULL;
		rc = api_result_csv("response.frequency", txt, &csv, &err);
		int lines = 0;
		for (const char *q = csv; q && *q; q++)
			lines += *q == '\n';
		CHECK(rc == 0 && csv && strncmp(csv, "frequency_hz,magnitude,phase_rad\n", 33) == 0 &&
			  lines == 82,
		      "response.frequency: CSV of a header and 81 rows (%d lines, %.32s)", lines,
		      csv ? csv : err.message);
		free(txt);
		free(csv);
	}
	json_decref(res);

	/* bad grids and points */
	const char *grids[][4] = {
	    {"a grid past 1 kHz", "{\"min\":\"1 Hz\",\"max\":\"2 kHz\",\"points\":10}", "limit_exceeded",
	     "params.frequency.max"},
	    {"more than 20000 points", "{\"min\":\"1 Hz\",\"max\":\"20 Hz\",\"points\":20001}",
	     "limit_exceeded", "params.frequency.points"},
	    {"a single point", "{\"min\":\"1 Hz\",\"max\":\"20 Hz\",\"points\":1}", "invalid_value",
	     "params.frequency.points"},
	    {"max below min", "{\"min\":\"20 Hz\",\"max\":\"2 Hz\",\"points\":10}", "invalid_value",
	     "params.frequency.max"},
	    {"a negative min", "{\"min\":\"-1 Hz\",\"max\":\"2 Hz\",\"points\":10}", "invalid_value",
	     "params.frequency.min"},
	    {"a frequency in metres", "{\"min\":\"1 m\",\"max\":\"2 Hz\",\"points\":10}", "wrong_dimension",
	     "params.frequency.min"},
	    {"an unknown grid key", "{\"min\":\"1 Hz\",\"max\":\"2 Hz\",\"step\":3}", "unknown_field",
	     "params.frequency.step"},
	};
	for (size_t i = 0; i < sizeof grids / sizeof grids[0]; i++) {
		snprintf(
		    body, sizeof body,
		    "{\"kind\":\"response.frequency\",\"model\":%s,\"params\":{\"input\":{\"at\":\"bit\"},"
		    "\"output\":{\"at\":\"bit\"},\"frequency\":%s}}",
		    bar_model, grids[i][1]);
		char name[128];
		snprintf(name, sizeof name, "response.frequency: %s", grids[i][0]);
		expect_error(name, 1, 422, grids[i][2], grids[i][3], body);
	}
	const char *pts[][4] = {
	    {"an output below the bit", "\"input\":{\"at\":\"bit\"},\"output\":{\"at\":\"400 m\"}",
	     "limit_exceeded", "params.output.at"},
	    {"no input", "\"output\":{\"at\":\"bit\"}", "missing_field", "params.input"},
	    {"the lateral field",
	     "\"field\":\"lateral\",\"input\":{\"at\":\"bit\"},\"output\":{\"at\":\"bit\"}", "invalid_value",
	     "params.field"},
	    {"an unknown quantity",
	     "\"input\":{\"at\":\"bit\"},\"output\":{\"at\":\"bit\"},\"quantity\":\"jerk\"", "invalid_value",
	     "params.quantity"},
	    {"quantities that disagree",
	     "\"input\":{\"at\":\"bit\"},\"output\":{\"at\":\"bit\",\"quantity\":\"force\"},"
	     "\"quantity\":\"velocity\"",
	     "invalid_value", "params.output.quantity"},
	    {"an unknown parameter", "\"input\":{\"at\":\"bit\"},\"output\":{\"at\":\"bit\"},\"rpm\":3",
	     "unknown_field", "params.rpm"},
	};
	for (size_t i = 0; i < sizeof pts / sizeof pts[0]; i++) {
		snprintf(body, sizeof body,
			 "{\"kind\":\"response.frequency\",\"model\":%s,\"params\":{%s,\"frequency\":"
			 "{\"min\":\"1 Hz\",\"max\":\"2 Hz\",\"points\":4}}}",
			 bar_model, pts[i][1]);
		char name[128];
		snprintf(name, sizeof name, "response.frequency: %s", pts[i][0]);
		expect_error(name, 1, 422, pts[i][2], pts[i][3], body);
	}
}

/* ---- response.time: a short stiff collar hung on a soft hook is a one-degree-of-freedom
 * oscillator; its response from rest to F0 sin(W t) at the bit is the closed form below. */
static double sdof_sine(double t, double m, double k, double c, double F0, double W)
{
	double wn = sqrt(k / m), z = c / (2 * sqrt(k * m)), wd = wn * sqrt(1 - z * z);
	double X = F0 / hypot(k - m * W * W, c * W), phi = atan2(c * W, k - m * W * W);
	double A = X * sin(phi), B = (z * wn * A - X * W * cos(phi)) / wd;
	return X * sin(W * t - phi) + exp(-z * wn * t) * (A * cos(wd * t) + B * sin(wd * t));
}

static void time_tests(void)
{
	/* a 10 m, 8 in x 2.8 in collar (2215 kg, EA/L = 6.0e8 N/m) on a 1000 kg top mass, 1e6 N/m
	 * spring and 2e4 N s/m damper: M = 3215 kg, f_n = 2.8 Hz, zeta = 0.18 */
	const char *model = "{\"material\":{\"youngs_modulus\":\"210 GPa\",\"density\":\"7800 kg/m3\"},"
			    "\"sections\":[{\"name\":\"dc\",\"length\":\"10 m\",\"outer_diameter\":\"8 in\","
			    "\"inner_diameter\":\"2.8 in\"}],\"top\":{\"axial\":{\"mass\":\"1000 kg\","
			    "\"stiffness\":\"1e6 N/m\",\"damping\":\"20000 N*s/m\"}}}";
	char body[4096];
	snprintf(body, sizeof body,
		 "{\"kind\":\"response.time\",\"model\":%s,\"params\":{\"input\":{\"at\":\"bit\"},"
		 "\"output\":{\"at\":\"bit\"},\"excitation\":{\"type\":\"sine\",\"amplitude\":\"15 kN\","
		 "\"frequency\":\"1.85 Hz\"},\"duration\":\"4 s\",\"dt\":\"2 ms\"}}",
		 model);
	json_t *res = NULL;
	api_error err;
	int rc = run_req(body, &res, &err);
	CHECK(rc == 0, "response.time runs (%s %s)", err.code, err.message);
	if (rc == 0) {
		const json_t *t = json_object_get(res, "time_s"), *v = json_object_get(res, "value");
		size_t n = json_array_size(t);
		CHECK(n == 2001 && json_array_size(v) == n,
		      "response.time: time_s and value hold 2001 "
		      "samples over 4 s at 2 ms (%zu, %zu)",
		      n, json_array_size(v));
		double A = M_PI / 4 * (pow(8 * IN, 2) - pow(2.8 * IN, 2)), M = 1000 + 7800 * A * 10;
		double d = 0, r = 0;
		for (size_t i = 0; i < n; i++) {
			double ti = json_number_value(json_array_get(t, i));
			double ref = sdof_sine(ti, M, 1e6, 2e4, 15e3, 2 * M_PI * 1.85);
			double e = json_number_value(json_array_get(v, i)) - ref;
			d += e * e;
			r += ref * ref;
		}
		/* 1 %: the collar is not rigid; its compliance L/EA is 1.7e-3 of the hook's and its
		 * first own mode (~130 Hz) is 70 times the forcing, so the one-degree-of-freedom model
		 * is right to a few 1e-3; the FFT's own tolerance is 1e-3 */
		CHECK(sqrt(d / r) < 0.01,
		      "response.time: the bit displacement of a collar on a soft hook "
		      "matches the forced oscillator from rest within 1 %% RMS (%.2e)",
		      sqrt(d / r));
		CHECK_REL(json_number_value(json_array_get(t, 1)), 0.002, 1e-9, "response.time: step dt");
		char *txt = json_dumps(res, JSON_COMPACT), *csv = NULL;
		rc = api_result_csv("response.time", txt, &csv, &err);
		CHECK(rc == 0 && csv && strncmp(csv, "time_s,value\n", 13) == 0,
		      "response.time: CSV header "
		      "time_s,value (%.12s)",
		      csv ? csv : err.message);
		free(txt);
		free(csv);
	}
	json_decref(res);

	const char *bad[][4] = {
	    {"an excitation of unknown type", "{\"type\":\"chirp\",\"amplitude\":\"1 kN\"}", "invalid_value",
	     "params.excitation.type"},
	    {"a sine without frequency", "{\"type\":\"sine\",\"amplitude\":\"1 kN\"}", "missing_field",
	     "params.excitation.frequency"},
	    {"an amplitude in metres", "{\"type\":\"sine\",\"amplitude\":\"1 m\",\"frequency\":\"1 Hz\"}",
	     "wrong_dimension", "params.excitation.amplitude"},
	};
	for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
		snprintf(body, sizeof body,
			 "{\"kind\":\"response.time\",\"model\":%s,\"params\":{\"input\":{\"at\":\"bit\"},"
			 "\"output\":{\"at\":\"bit\"},\"excitation\":%s,\"duration\":\"4 s\"}}",
			 model, bad[i][1]);
		char name[128];
		snprintf(name, sizeof name, "response.time: %s", bad[i][0]);
		expect_error(name, 1, 422, bad[i][2], bad[i][3], body);
	}
	snprintf(body, sizeof body,
		 "{\"kind\":\"response.time\",\"model\":%s,\"params\":{\"input\":{\"at\":\"bit\"},"
		 "\"output\":{\"at\":\"bit\"},\"excitation\":{\"type\":\"sine\",\"amplitude\":\"1 kN\","
		 "\"frequency\":\"1 Hz\"},\"duration\":\"7200 s\"}}",
		 model);
	expect_error("response.time: a window past one hour", 1, 422, "limit_exceeded", "params.duration",
		     body);
}

/* ---- shock_absorber: tests/cases/shock-subs-section-3-2-7.json through the api ----------- */
static void shock_tests(void)
{
	char body[8192];
	const char *grid = "{\"min\":\"0.2 Hz\",\"max\":\"30 Hz\",\"points\":299}";
	snprintf(
	    body, sizeof body,
	    "{\"kind\":\"shock_absorber\",\"model\":%s,\"params\":{\"subs\":["
	    "{\"name\":\"sub1\",\"stiffness\":\"80000 lbf/in\",\"damping\":\"800 N*s/m\"},"
	    "{\"name\":\"sub2\",\"stiffness\":\"50000 lbf/in\",\"damping\":\"500 N*s/m\"},"
	    "{\"name\":\"sub3\",\"stiffness\":\"30000 lbf/in\",\"damping\":\"300 N*s/m\"}],"
	    "\"frequency\":%s,\"operating\":{\"rpm_min\":\"60 rpm\",\"rpm_max\":\"200 rpm\",\"order\":3}}}",
	    T31_PLAIN, grid);
	json_t *res = NULL, *frf = NULL;
	api_error err;
	int rc = run_req(body, &res, &err);
	CHECK(rc == 0, "shock_absorber: the sec. 3.2.7 case runs (%s %s)", err.code, err.message);
	/* the string's own bit receptance 1/D_bb, from response.frequency on the same grid */
	char fb[8192];
	snprintf(fb, sizeof fb,
		 "{\"kind\":\"response.frequency\",\"model\":%s,\"params\":{\"input\":{\"at\":\"bit\"},"
		 "\"output\":{\"at\":\"bit\"},\"frequency\":%s}}",
		 T31_PLAIN, grid);
	int rc2 = run_req(fb, &frf, &err);
	CHECK(rc2 == 0, "shock_absorber: the bit receptance of the plain string runs (%s)", err.message);
	if (rc == 0 && rc2 == 0) {
		const json_t *cases = json_object_get(res, "cases");
		CHECK(json_array_size(cases) == 4,
		      "shock_absorber: cases[] holds none, sub1, sub2, sub3 (%zu)", json_array_size(cases));
		const char *want[4] = {"none", "sub1", "sub2", "sub3"};
		static double bd[4][300], bf[4][300], fr[300];
		size_t n = 0;
		int named = 1, sized = 1;
		for (size_t i = 0; i < 4 && i < json_array_size(cases); i++) {
			const json_t *c = json_array_get(cases, i);
			size_t n1, n2, n3;
			named &= json_is_string(json_object_get(c, "name")) &&
				 strcmp(json_string_value(json_object_get(c, "name")), want[i]) == 0;
			nums(json_object_get(c, "frequency_hz"), &n1, fr, 300);
			nums(json_object_get(c, "bit_displacement"), &n2, bd[i], 300);
			nums(json_object_get(c, "bit_force"), &n3, bf[i], 300);
			sized &= n1 == 299 && n2 == 299 && n3 == 299;
			n = n1;
		}
		CHECK(named, "shock_absorber: cases[].name in order");
		CHECK(sized,
		      "shock_absorber: cases[].frequency_hz, bit_displacement, bit_force of 299 points");
		/* Independent of the shock code path: a massless sub (k_s, c_s) directly above a
		 * massless free bit is in series with the string: compliance 1/D + 1/Z with
		 * Z = k_s + i w c_s, and bit stiffness (1/D + 1/Z)^-1. 1e-6: both are exact
		 * condensations; 12-digit canonical inputs. */
		static double mag[300], ph[300];
		size_t nm, np;
		nums(json_object_get(frf, "magnitude"), &nm, mag, 300);
		nums(json_object_get(frf, "phase_rad"), &np, ph, 300);
		const double ks[4] = {0, 80000 * 4.4482216152605 / IN, 50000 * 4.4482216152605 / IN,
				      30000 * 4.4482216152605 / IN};
		const double cs[4] = {0, 800, 500, 300};
		double worst = 0;
		for (int s = 0; s < 4 && sized && nm == n; s++)
			for (size_t i = 0; i < n; i++) {
				double complex recv = mag[i] * cexp(I * ph[i]);
				double complex Z = ks[s] + I * 2 * M_PI * fr[i] * cs[s];
				double complex comp = s ? recv + 1 / Z : recv;
				worst = fmax(worst, fabs(bd[s][i] - cabs(comp)) / cabs(comp));
				worst = fmax(worst, fabs(bf[s][i] - 1 / cabs(comp)) * cabs(comp));
			}
		CHECK(sized && nm == n && worst < 1e-6,
		      "shock_absorber: bit displacement and force = the series sub on the string's bit "
		      "receptance (response.frequency) within 1e-6 (worst %.2e)",
		      worst);
		/* The case's expected behaviour: bit displacement amplified at most frequencies, more
		 * so for softer subs; bit force reduced, more so for softer subs (geometric means). */
		double lgd[4] = {0}, lgf[4] = {0};
		int amplified[4] = {0};
		for (int s = 1; s < 4 && sized; s++)
			for (size_t i = 0; i < n; i++) {
				lgd[s] += log(bd[s][i] / bd[0][i]) / (double)n;
				lgf[s] += log(bf[s][i] / bf[0][i]) / (double)n;
				amplified[s] += bd[s][i] > bd[0][i];
			}
		CHECK(sized && amplified[1] > (int)n / 2 && amplified[2] > (int)n / 2 &&
			  amplified[3] > (int)n / 2,
		      "shock_absorber: every sub amplifies the bit displacement at most frequencies "
		      "(%d, %d, %d of %zu)",
		      amplified[1], amplified[2], amplified[3], n);
		CHECK(lgd[3] > lgd[2] && lgd[2] > lgd[1] && lgd[1] > 0,
		      "shock_absorber: softer subs amplify the bit displacement more (mean log ratios %.3f "
		      "%.3f %.3f)",
		      lgd[1], lgd[2], lgd[3]);
		CHECK(lgf[3] < lgf[2] && lgf[2] < lgf[1] && lgf[1] < 0,
		      "shock_absorber: the bit force is reduced, more by softer subs (%.3f %.3f %.3f)",
		      lgf[1], lgf[2], lgf[3]);
		int moved = 0;
		for (size_t s = 1; s < 4; s++) {
			const json_t *sm = json_object_get(json_array_get(cases, s), "summary");
			double f1 = json_number_value(json_object_get(sm, "first_frequency_hz"));
			double f0 = json_number_value(json_object_get(sm, "first_frequency_without_hz"));
			/* Table 3.2: 1.194 Hz, set by the hook; a sub at the bit hardly moves it */
			moved |= !(fabs(f0 - 1.194) < 2e-3 && fabs(f1 - f0) < 0.02 * f0);
		}
		CHECK(!moved, "shock_absorber: the first mode (1.194 Hz, Table 3.2) moves by less than 2 %% "
			      "with any sub");
		char *txt = json_dumps(res, JSON_COMPACT), *csv = NULL;
		rc = api_result_csv("shock_absorber", txt, &csv, &err);
		CHECK(rc == 0 && csv && strchr(csv, '\n'), "shock_absorber: a CSV table (%.*s)",
		      csv ? (int)strcspn(csv, "\n") : 0, csv ? csv : "");
		free(txt);
		free(csv);
	}
	json_decref(res);
	json_decref(frf);

	const char *bad[][4] = {
	    {"a negative sub stiffness", "\"subs\":[{\"stiffness\":\"-5 kN/m\"}]", "invalid_value",
	     "params.subs[0].stiffness"},
	    {"a sub without stiffness", "\"subs\":[{\"name\":\"a\",\"damping\":\"5 N*s/m\"}]",
	     "missing_field", "params.subs[0].stiffness"},
	    {"a sub below the bit", "\"subs\":[{\"stiffness\":\"5 MN/m\",\"at\":\"600 m\"}]",
	     "limit_exceeded", "params.subs[0].at"},
	    {"a design without operating band",
	     "\"design\":{\"stiffness_min\":\"1 MN/m\",\"stiffness_max\":\"9 MN/m\","
	     "\"max_displacement_amplification\":1.3}",
	     "missing_field", "params.operating"},
	};
	for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
		snprintf(body, sizeof body,
			 "{\"kind\":\"shock_absorber\",\"model\":%s,\"params\":{%s,\"frequency\":%s}}",
			 T31_PLAIN, bad[i][1], grid);
		char name[128];
		snprintf(name, sizeof name, "shock_absorber: %s", bad[i][0]);
		expect_error(name, 1, 422, bad[i][2], bad[i][3], body);
	}
	snprintf(body, sizeof body,
		 "{\"kind\":\"shock_absorber\",\"model\":%s,\"params\":{\"frequency\":{\"min\":\"1 Hz\","
		 "\"max\":\"5000 Hz\",\"points\":9}}}",
		 T31_PLAIN);
	expect_error("shock_absorber: a grid past 1 kHz", 1, 422, "limit_exceeded", "params.frequency.max",
		     body);
	/* 65 subs */
	size_t off = (size_t)snprintf(body, sizeof body,
				      "{\"kind\":\"shock_absorber\",\"model\":%s,\"params\":"
				      "{\"frequency\":%s,\"subs\":[",
				      T31_PLAIN, grid);
	for (int i = 0; i < 65; i++)
		off += (size_t)snprintf(body + off, sizeof body - off, "%s{\"stiffness\":%d}", i ? "," : "",
					1000000 + i);
	snprintf(body + off, sizeof body - off, "]}}");
	expect_error("shock_absorber: 65 subs", 1, 422, "limit_exceeded", "params.subs", body);
}

/* ---- identify.surface --------------------------------------------------------------------- */

/* The surface records of the Table 3.1 string for a known bit force, from the fine-mesh FEM
 * with HHT integration (fem_bar.h; independent of the engine). */
typedef struct {
	int ns, every, n;
	double *force, *disp, *bit_disp;
} rec_ctx;

static void rec_fn(void *ctx, int step, double t, const fem_bar *f, const double *u, const double *v,
		   const double *a)
{
	rec_ctx *r = ctx;
	(void)t;
	if (step % r->every || step / r->every >= r->n)
		return;
	int i = step / r->every;
	r->force[i] = fem_bar_tension_top(f, r->ns, u, v, a);
	r->disp[i] = u[r->ns];
	r->bit_disp[i] = u[f->nn - 1];
}

#define SIG_F0 2.2e4
#define SIG_HZ 2.385
static double load_fn(void *ctx, double t)
{
	(void)ctx;
	return SIG_F0 * sin(2 * M_PI * SIG_HZ * t);
}

static int surface_records(int n, double dto, rec_ctx *rc)
{
	fem_seg seg[7];
	static const double ro[7] = {6.0, 4.0, 2.5, 3.0, 4.0, 4.5, 5.5},
			    len[7] = {5, 5, 200, 200, 50, 40, 30};
	for (int i = 0; i < 7; i++) {
		double A = M_PI * (pow(ro[i] * IN, 2) - pow(1.4 * IN, 2));
		seg[i] = (fem_seg){FEM_SEG_BAR, len[i], 210e9 * A, 7800 * A, 100, 0, 0};
	}
	fem_bar fb;
	if (fem_bar_build(&fb, seg, 7, 1.0, 23765, 1e7, 40000, 0) != 0)
		return -1;
	rc->ns = fem_bar_node(&fb, 10.0);
	rc->every = 2;
	rc->n = n;
	/* alpha -0.05 damps only the mesh's top modes; 0.5 ms resolves the 9 Hz content to 1e-4 */
	int st = fem_bar_hht(&fb, -0.05, dto / 2, (n - 1) * 2, fb.nn - 1, load_fn, NULL, rec_fn, rc);
	fem_bar_free(&fb);
	return st;
}

static void write_file(const char *id, const char *text)
{
	char path[512];
	snprintf(path, sizeof path, "%s/%s", updir, id);
	FILE *f = fopen(path, "w");
	if (f) {
		fputs(text, f);
		fclose(f);
	}
}

static char *surface_request(const char *upload, const char *channels, const char *extra)
{
	static char body[8192];
	snprintf(body, sizeof body,
		 "{\"kind\":\"identify.surface\",\"model\":%s,\"params\":{\"upload\":\"%s\",\"sensor\":"
		 "\"surface\",\"channels\":%s%s}}",
		 T31_MODEL, upload, channels, extra ? extra : "");
	return body;
}

static double rms_rel(const json_t *got, const double *want, int n)
{
	double d = 0, r = 0;
	for (int i = 0; i < n; i++) {
		double e = json_number_value(json_array_get(got, (size_t)i)) - want[i];
		d += e * e;
		r += want[i] * want[i];
	}
	return sqrt(d / r);
}

static void surface_tests(void)
{
	const double dto = 0.001, T = 8.0;
	int n = (int)lround(T / dto) + 1;
	rec_ctx rc = {0, 0, 0, calloc((size_t)n, 8), calloc((size_t)n, 8), calloc((size_t)n, 8)};
	double *ftrue = calloc((size_t)n, 8);
	int st = surface_records(n, dto, &rc);
	CHECK(st == 0, "identify.surface: the FEM reference integrates (%d)", st);
	for (int i = 0; i < n; i++)
		ftrue[i] = load_fn(NULL, i * dto);
	/* the log in SI, and the same log in kN and mm with the units in its header */
	size_t cap = (size_t)n * 96 + 256, o1 = 0, o2 = 0;
	char *si = malloc(cap), *kn = malloc(cap);
	o1 += (size_t)snprintf(si, cap,
			       "# Table 3.1 string, FEM reference, sine bit force\ntime,hookload,disp\n");
	o2 += (size_t)snprintf(kn, cap, "t [s],hookload [kN],disp [mm]\n");
	for (int i = 0; i < n; i++) {
		o1 += (size_t)snprintf(si + o1, cap - o1, "%.6f,%.10g,%.10g\n", i * dto, rc.force[i],
				       rc.disp[i]);
		o2 += (size_t)snprintf(kn + o2, cap - o2, "%.6f,%.10g,%.10g\n", i * dto, rc.force[i] / 1e3,
				       rc.disp[i] * 1e3);
	}
	write_file("sine-si", si);
	write_file("sine-kn", kn);
	/* compare over the record minus its last 0.5 s (the bit at t needs sensor data up to one
	 * wave travel time, 0.1 s, after t; the engine test's margin) */
	int nc = n - 500;
	const char *ch_si = "{\"time\":\"time\",\"force\":\"hookload\",\"displacement\":\"disp\"}";
	const char *ch_kn = "{\"time\":\"t\",\"force\":\"hookload\",\"displacement\":\"disp\"}";
	const char *ids[2] = {"sine-si", "sine-kn"}, *chs[2] = {ch_si, ch_kn};
	for (int k = 0; k < 2; k++) {
		json_t *res = NULL;
		api_error err;
		int r = run_req(surface_request(ids[k], chs[k], NULL), &res, &err);
		CHECK(r == 0, "identify.surface (%s): runs (%s %s)", ids[k], err.code, err.message);
		if (r)
			continue;
		const json_t *t = json_object_get(res, "time_s"), *bf = json_object_get(res, "bit_force"),
			     *bd = json_object_get(res, "bit_displacement");
		CHECK(json_array_size(t) == (size_t)n && json_array_size(bf) == (size_t)n &&
			  json_array_size(bd) == (size_t)n,
		      "identify.surface (%s): time_s, bit_force, bit_displacement of %d samples", ids[k], n);
		if (json_array_size(bf) < (size_t)nc || json_array_size(bd) < (size_t)nc) {
			json_decref(res);
			continue;
		}
		/* 3 % (the bar): the FEM is converged to ~1e-4 (mesh, step); the identified
		 * force carries the 1 ms sampling of the records (test_surface.c) */
		double ef = rms_rel(bf, ftrue, nc), ex = rms_rel(bd, rc.bit_disp, nc);
		CHECK(ef < 0.03, "identify.surface (%s): bit force within 3 %% RMS of the FEM's (%.2e)",
		      ids[k], ef);
		CHECK(ex < 0.03, "identify.surface (%s): bit displacement within 3 %% RMS (%.2e)", ids[k],
		      ex);
		double ru = json_number_value(json_object_get(res, "reliable_until_s"));
		CHECK(ru > T - 0.2 && ru < T - 0.05,
		      "identify.surface: reliable_until_s is the record end less "
		      "the 0.1 s travel time to the bit (%g)",
		      ru);
		if (k == 0) {
			char *txt = json_dumps(res, JSON_COMPACT), *csv = NULL;
			r = api_result_csv("identify.surface", txt, &csv, &err);
			CHECK(r == 0 && csv && strncmp(csv, "time_s,bit_force,bit_displacement\n", 34) == 0,
			      "identify.surface: CSV header time_s,bit_force,bit_displacement");
			free(txt);
			free(csv);
		}
		json_decref(res);
	}
	/* units given in the request instead of the header */
	{
		json_t *res = NULL;
		api_error err;
		char *bare = malloc(cap);
		size_t o = (size_t)snprintf(bare, cap, "t,hookload,disp\n");
		memcpy(bare + o, strchr(kn, '\n') + 1, strlen(strchr(kn, '\n') + 1) + 1);
		write_file("sine-kn-bare", bare);
		free(bare);
		int r = run_req(
		    surface_request("sine-kn-bare",
				    "{\"time\":\"t\",\"force\":\"hookload\",\"displacement\":\"disp\","
				    "\"units\":{\"force\":\"kN\",\"displacement\":\"mm\"}}",
				    NULL),
		    &res, &err);
		double ef = r == 0 ? rms_rel(json_object_get(res, "bit_force"), ftrue, nc) : 1;
		CHECK(r == 0 && ef < 0.03,
		      "identify.surface: channel units in the request (kN, mm) "
		      "(%s, %.2e)",
		      err.message, ef);
		json_decref(res);
	}

	/* bad logs and channels */
	write_file("ragged", "time,hookload,disp\n0,1,2\n0.001,1\n0.002,1,2\n0.003,1,2\n0.004,1,2\n");
	write_file("letters", "time,hookload,disp\n0,1,2\n0.001,1,2\n0.002,abc,2\n0.003,1,2\n0.004,1,2\n");
	write_file("backwards", "time,hookload,disp\n0.004,1,2\n0.003,1,2\n0.002,1,2\n0.001,1,2\n0,1,2\n");
	write_file("stutter", "time,hookload,disp\n0,1,2\n0.001,1,2\n0.002,1,2\n0.0015,1,2\n0.004,1,2\n");
	/* 1 % jitter is the tolerance (SURF_MAX_JITTER); 5 % on one step is past it, 0.2 % is not */
	char uneven[4096], jitter[4096];
	size_t ou = (size_t)snprintf(uneven, sizeof uneven, "time,hookload,disp\n"),
	       oj = (size_t)snprintf(jitter, sizeof jitter, "time,hookload,disp\n");
	for (int i = 0; i < 40; i++) {
		ou += (size_t)snprintf(uneven + ou, sizeof uneven - ou, "%.6f,%d,%d\n",
				       i * 0.01 + (i == 20 ? 0.0005 : 0), i, i);
		oj += (size_t)snprintf(jitter + oj, sizeof jitter - oj, "%.6f,%d,%d\n",
				       i * 0.01 + (i % 2 ? 0.00002 : 0), i, i);
	}
	write_file("uneven", uneven);
	write_file("jitter", jitter);
	/* an upload past a cap is refused by the server before it is read (tests/http); at the
	 * api a log is inspected line by line: the ragged and the non-numeric rows */
	for (int k = 0; k < 2; k++) {
		char path[512], *info = NULL;
		api_error err;
		memset(&err, 0, sizeof err);
		snprintf(path, sizeof path, "%s/%s", updir, k ? "letters" : "ragged");
		int r = api_log_inspect(path, &info, &err);
		CHECK(r != 0 && err.http_status == 422 && strcmp(err.code, "invalid_log") == 0 &&
			  strstr(err.message, k ? "line 4" : "line 3") &&
			  strstr(err.message, k ? "column 2" : "column"),
		      "api_log_inspect: a %s is 422 invalid_log naming line and column (%d %s: %s)",
		      k ? "non-numeric cell" : "ragged row", err.http_status, err.code, err.message);
		free(info);
	}
	const char *chs3 = "{\"time\":\"time\",\"force\":\"hookload\",\"displacement\":\"disp\"}";
	json_t *res = NULL;
	api_error err;
	int r = run_req(surface_request("ragged", chs3, NULL), &res, &err);
	CHECK(r == 2 && err.http_status == 422 && strcmp(err.code, "invalid_log") == 0 &&
		  strstr(err.message, "line 3"),
	      "identify.surface: a ragged row is 422 invalid_log naming line 3 (%d %s: %s)", err.http_status,
	      err.code, err.message);
	json_decref(res);
	r = run_req(surface_request("letters", chs3, NULL), &res, &err);
	CHECK(r == 2 && err.http_status == 422 && strcmp(err.code, "invalid_log") == 0 &&
		  strstr(err.message, "line 4") && strstr(err.message, "column 2"),
	      "identify.surface: a non-numeric cell is 422 invalid_log naming line 4, column 2 (%d %s: %s)",
	      err.http_status, err.code, err.message);
	json_decref(res);
	expect_error("identify.surface: a force channel not in the log", 2, 422, "invalid_value",
		     "params.channels.force",
		     surface_request(
			 "sine-si", "{\"time\":\"time\",\"force\":\"wob\",\"displacement\":\"disp\"}", NULL));
	expect_error("identify.surface: a time channel not in the log", 2, 422, "invalid_value",
		     "params.channels.time",
		     surface_request("sine-si",
				     "{\"time\":\"clock\",\"force\":\"hookload\",\"displacement\":\"disp\"}",
				     NULL));
	expect_error("identify.surface: a time column that decreases", 2, 422, "invalid_log",
		     "params.channels.time", surface_request("backwards", chs3, NULL));
	expect_error("identify.surface: a time column that steps back", 2, 422, "invalid_log",
		     "params.channels.time", surface_request("stutter", chs3, NULL));
	expect_error("identify.surface: one step 5 % off the mean", 2, 422, "invalid_log",
		     "params.channels.time", surface_request("uneven", chs3, NULL));
	r = run_req(surface_request("jitter", chs3, NULL), &res, &err);
	CHECK(r == 0, "identify.surface: a 0.2 %% sampling jitter is accepted (%s)", err.message);
	json_decref(res);
	expect_error("identify.surface: an upload that does not exist", 2, 422, "invalid_value",
		     "params.upload", surface_request("0123456789abcdef", chs3, NULL));
	expect_error("identify.surface: an upload id with a slash", 1, 422, "invalid_value", "params.upload",
		     surface_request("../etc", chs3, NULL));
	expect_error("identify.surface: both displacement and acceleration", 1, 422, "invalid_value",
		     "params.channels",
		     surface_request("sine-si",
				     "{\"time\":\"time\",\"force\":\"hookload\",\"displacement\":\"disp\","
				     "\"acceleration\":\"acc\"}",
				     NULL));
	expect_error("identify.surface: no motion channel", 1, 422, "missing_field", "params.channels",
		     surface_request("sine-si", "{\"time\":\"time\",\"force\":\"hookload\"}", NULL));
	expect_error("identify.surface: an unknown channel role", 1, 422, "unknown_field",
		     "params.channels.rpm",
		     surface_request("sine-si",
				     "{\"time\":\"time\",\"force\":\"hookload\",\"disp"
				     "lacement\":\"disp\",\"rpm\":\"x\"}",
				     NULL));
	expect_error("identify.surface: a force unit of the wrong dimension", 1, 422, "wrong_dimension",
		     "params.channels.units.force",
		     surface_request("sine-si",
				     "{\"time\":\"time\",\"force\":\"hookload\",\"displacement\":\"disp\","
				     "\"units\":{\"force\":\"mm\"}}",
				     NULL));
	expect_error("identify.surface: a header unit of the wrong dimension", 2, 422, "wrong_dimension",
		     "params.channels.force",
		     surface_request("sine-kn",
				     "{\"time\":\"t\",\"force\":\"disp\",\"displacement\":\"hookload\"}",
				     NULL));
	char body[8192];
	snprintf(body, sizeof body,
		 "{\"kind\":\"identify.surface\",\"model\":%s,\"params\":{\"upload\":\"sine-si\",\"sensor\":"
		 "\"downhole\",\"channels\":%s}}",
		 T31_MODEL, chs3);
	expect_error("identify.surface: a sensor the model does not have", 1, 422, "invalid_value",
		     "params.sensor", body);
	free(si);
	free(kn);
	free(rc.force);
	free(rc.disp);
	free(rc.bit_disp);
	free(ftrue);
}

static void cleanup(void)
{
	static const char *const files[] = {"sine-si",	 "sine-kn", "sine-kn-bare", "ragged", "letters",
					    "backwards", "stutter", "uneven",	    "jitter"};
	char path[512];
	for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
		snprintf(path, sizeof path, "%s/%s", updir, files[i]);
		unlink(path);
	}
	rmdir(updir);
}

int main(void)
{
	if (!mkdtemp(updir)) {
		CHECK(0, "a temporary uploads directory (%s)", strerror(errno));
		return check_done();
	}
	frequency_tests();
	time_tests();
	shock_tests();
	surface_tests();
	cleanup();
	return check_done();
}
