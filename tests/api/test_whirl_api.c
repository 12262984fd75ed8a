/* tests/api/test_whirl_api.c: the whirl kinds (whirl.kinematics, whirl.lumped, whirl.fem)
 * through api/api.h: requests prepared, run and tabulated as the server does; the thesis'
 * lumped case (tests/cases/whirl-lumped-chapter-5.json) through the API; the binding result
 * fields of DESIGN 5.4; and bad input refused with a 422, a machine code and the path of the
 * field at api_job_prepare, before anything runs. */
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api.h"
#include "check.h"

/* ---- helpers --------------------------------------------------------------------------- */

/* Prepares body; on success runs it. Returns the parsed result (new reference) or NULL, with
 * the spec's canonical request kept in *spec (caller frees) when spec is non-NULL. */
static json_t *run_body(const char *name, const char *body, api_job_spec *spec_out, double *seconds)
{
	api_job_spec spec = {0};
	api_error err = {0};
	json_t *res = NULL;
	char *text = NULL;
	if (api_job_prepare(body, strlen(body), &spec, &err) != 0) {
		CHECK(0, "%s: prepares (%d %s at %s: %s)", name, err.http_status, err.code, err.path,
		      err.message);
		return NULL;
	}
	double t0 = eng_now();
	int rc = api_job_run(spec.canonical, "/nonexistent", NULL, &text, &err);
	if (seconds)
		*seconds = eng_now() - t0;
	CHECK(rc == 0, "%s: runs (%s %s)", name, rc ? err.code : "ok", rc ? err.message : "");
	if (rc == 0)
		res = json_loads(text, 0, NULL);
	free(text);
	if (spec_out)
		*spec_out = spec;
	else
		api_job_spec_free(&spec);
	return res;
}

/* The request must fail at api_job_prepare with status, code and path. */
static void expect_error(const char *name, const char *body, int status, const char *code, const char *path)
{
	api_job_spec spec = {0};
	api_error err = {0};
	int rc = api_job_prepare(body, strlen(body), &spec, &err);
	CHECK(rc == -1 && err.http_status == status && strcmp(err.code, code) == 0 && strcmp(err.path, path) == 0 &&
		  err.message[0] != 0,
	      "%s: %d %s at %s (got %s%d %s at \"%s\": %s)", name, status, code, path, rc ? "" : "success, ",
	      err.http_status, err.code, err.path, err.message);
	if (rc == 0)
		api_job_spec_free(&spec);
}

static double num_at(const json_t *o, const char *a, const char *b)
{
	const json_t *v = json_object_get(o, a);
	if (b)
		v = json_object_get(v, b);
	return json_is_number(v) ? json_number_value(v) : NAN;
}

static const char *str_at(const json_t *o, const char *a, const char *b)
{
	const json_t *v = json_object_get(json_object_get(o, a), b);
	return json_is_string(v) ? json_string_value(v) : "";
}

/* Lines of a CSV text and whether its first line is header. */
static long csv_lines(const char *csv, const char *header)
{
	long n = 0;
	for (const char *c = csv; *c; c++)
		n += *c == '\n';
	return strncmp(csv, header, strlen(header)) == 0 ? n : -1;
}

/* A request body from a printf format (at most 8 kB). */
static char body_buf[8192];
static const char *body(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static const char *body(const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(body_buf, sizeof body_buf, fmt, ap);
	va_end(ap);
	return body_buf;
}

/* ---- whirl.lumped: the thesis case of chapter 5 ------------------------------------------ */

static void lumped_case(void)
{
	const char *dir = getenv("DRILLDYN_CASES");
	char path[1024];
	snprintf(path, sizeof path, "%s/whirl-lumped-chapter-5.json", dir ? dir : DRILLDYN_TEST_CASES);
	json_error_t je;
	json_t *cf = json_load_file(path, 0, &je);
	CHECK(cf != NULL, "case file %s loads (%s)", path, cf ? "ok" : je.text);
	if (!cf)
		return;
	char *req = json_dumps(json_object_get(cf, "request"), JSON_COMPACT);
	const json_t *ex = json_object_get(cf, "expected");
	api_job_spec spec = {0};
	double dt = 0;
	json_t *r = run_body("whirl.lumped thesis case", req, &spec, &dt);
	if (r) {
		/* closed form eq. 5.38-5.39: the case file prints 4 significant digits */
		CHECK_ABS(num_at(json_object_get(r, "closed_form"), "whirl_speed_hz", NULL),
			  num_at(ex, "closed_form", "whirl_speed_hz"), 5e-4,
			  "lumped case: closed_form.whirl_speed_hz vs the case file");
		CHECK_ABS(num_at(json_object_get(r, "closed_form"), "whirl_radius_m", NULL),
			  num_at(ex, "closed_form", "whirl_radius_m"), 5e-7,
			  "lumped case: closed_form.whirl_radius_m vs the case file");
		/* simulation (RK45 of eq. 5.31): the thesis prints -6.63 Hz and 6.03 mm, 3 digits
		 * (the engine gives -6.643 and 6.021, on the closed form): 0.5% */
		CHECK(strcmp(str_at(r, "simulation", "regime"), str_at(ex, "simulation", "regime")) == 0,
		      "lumped case: simulation.regime %s (case file: %s)", str_at(r, "simulation", "regime"),
		      str_at(ex, "simulation", "regime"));
		CHECK_REL(num_at(r, "simulation", "whirl_speed_hz"), num_at(ex, "simulation", "whirl_speed_hz"),
			  5e-3, "lumped case: simulation.whirl_speed_hz vs the case file");
		CHECK_REL(num_at(r, "simulation", "whirl_radius_m"), num_at(ex, "simulation", "whirl_radius_m"),
			  5e-3, "lumped case: simulation.whirl_radius_m vs the case file");
		const json_t *s = json_object_get(r, "simulation");
		size_t n = json_array_size(json_object_get(s, "time_s"));
		/* 4001 by default, raised to 64 per cycle of the fastest motion (docs/API-results.md 3) */
		CHECK(n >= 4001 && json_array_size(json_object_get(s, "x_m")) == n &&
			  json_array_size(json_object_get(s, "y_m")) == n &&
			  fabs(json_number_value(json_array_get(json_object_get(s, "time_s"), n - 1)) - 20.0) < 1e-9 &&
			  json_is_boolean(json_object_get(s, "contact")),
		      "lumped case: binding time_s, x_m, y_m (at least the 4001 default samples to 20 s) and contact");
		/* the stored orbit: over the last quarter the bit rolls on the wall beyond 5 mm */
		double rmin = INFINITY;
		for (size_t i = 3 * n / 4; i < n; i++)
			rmin = fmin(rmin, hypot(json_number_value(json_array_get(json_object_get(s, "x_m"), i)),
						json_number_value(json_array_get(json_object_get(s, "y_m"), i))));
		CHECK(rmin > 0.005, "lumped case: the stored orbit stays beyond the 5 mm clearance (%.3f mm)",
		      1e3 * rmin);
		CHECK(dt < 5.0, "lumped case: runs in %.2f s", dt);
		char *text = json_dumps(r, JSON_COMPACT), *csv = NULL;
		api_error err = {0};
		int rc = api_result_csv("whirl.lumped", text, &csv, &err);
		CHECK(rc == 0 && csv_lines(csv, "time_s,x_m,y_m,r_m\n") == (long)n + 1,
		      "lumped case: CSV time series, header and %zu rows", n);
		free(text);
		free(csv);
		json_decref(r);
	}
	/* the same request in other units is the same job (DESIGN 4: canonical SI numbers) */
	const char *other = "{\"kind\":\"whirl.lumped\",\"params\":{\"mass\":\"1.095 t\","
			    "\"stiffness\":\"213.1245 kN/m\",\"damping_ratio\":0.05,"
			    "\"contact_stiffness\":\"10000 kN/m\",\"clearance\":\"0.5 cm\","
			    "\"bit_radius\":\"0.1 m\",\"friction\":0.3,\"rotation_speed\":\"24 rpm\","
			    "\"unbalance_force\":\"1 kN\",\"duration\":\"20000 ms\"}}";
	api_job_spec s2 = {0};
	api_error err = {0};
	int rc = api_job_prepare(other, strlen(other), &s2, &err);
	CHECK(rc == 0 && spec.canonical && strcmp(s2.cache_key, spec.cache_key) == 0,
	      "lumped case in t, kN/m, cm, rpm, kN, ms: the same cache key (%s)", rc ? err.message : "");
	if (rc == 0)
		api_job_spec_free(&s2);
	api_job_spec_free(&spec);
	free(req);
	json_decref(cf);

	/* Fig. 5.11-5.12 through the API: a friction sweep and the critical friction */
	r = run_body("whirl.lumped sweep",
		     "{\"kind\":\"whirl.lumped\",\"params\":{\"mass\":\"1095 kg\",\"stiffness\":\"213124.5 N/m\","
		     "\"contact_stiffness\":\"1e7 N/m\",\"clearance\":\"5 mm\",\"bit_radius\":\"100 mm\","
		     "\"friction\":0.3,\"rotation_speed\":\"0.4 Hz\",\"unbalance_force\":\"1000 N\","
		     "\"output_points\":2,\"sweep\":{\"parameter\":\"friction\",\"values\":[0.1,0.2,0.3,0.5]}}}",
		     NULL, NULL);
	if (r) {
		const json_t *sw = json_object_get(r, "sweep"), *reg = json_object_get(sw, "regime");
		const json_t *ws = json_object_get(sw, "whirl_speed_hz"), *wr = json_object_get(sw, "whirl_radius_m");
		const json_t *cb = json_object_get(sw, "critical_friction_between");
		int ok = json_array_size(reg) == 4;
		for (int i = 0; ok && i < 4; i++)
			ok &= strcmp(json_string_value(json_array_get(reg, i)),
				     i < 2 ? "forward_synchronous" : "backward") == 0;
		CHECK(ok, "sweep mu 0.1 0.2 0.3 0.5: forward synchronous twice, then backward twice");
		CHECK(json_array_size(cb) == 2 && json_number_value(json_array_get(cb, 0)) == 0.2 &&
			  json_number_value(json_array_get(cb, 1)) == 0.3,
		      "sweep: critical friction between 0.2 and 0.3");
		/* sec. 5.3.4 (1): once backward, speed and radius do not depend on the friction;
		 * the runs differ by the regularised slip only (1e-3 R_b omega): 1e-3 */
		double w3 = json_number_value(json_array_get(ws, 2)), w5 = json_number_value(json_array_get(ws, 3));
		double r3 = json_number_value(json_array_get(wr, 2)), r5 = json_number_value(json_array_get(wr, 3));
		CHECK_REL(w5, w3, 1e-3, "sweep: backward whirl speed at mu 0.5 = at mu 0.3");
		CHECK_REL(r5, r3, 1e-3, "sweep: backward whirl radius at mu 0.5 = at mu 0.3");
		char *text = json_dumps(r, JSON_COMPACT), *csv = NULL;
		rc = api_result_csv("whirl.lumped", text, &csv, &err);
		CHECK(rc == 0 && csv_lines(csv, "friction,regime,steady,contact") == 5,
		      "sweep: CSV table of 4 rows under its header");
		free(text);
		free(csv);
		json_decref(r);
	}
}

/* ---- whirl.kinematics --------------------------------------------------------------------- */

static void kinematics_case(void)
{
	/* eq. 5.1: X = dR cos(W t) + r_c cos(theta_c + w t), Y likewise with sin; eq. 5.9 */
	double w = 2 * M_PI * 1.3, W = -2 * M_PI * 5.2, dR = 0.0047, rc = 0.0812, th = 35 * M_PI / 180;
	json_t *r = run_body("whirl.kinematics",
			     "{\"kind\":\"whirl.kinematics\",\"params\":{\"rotation_speed\":\"78 rpm\","
			     "\"whirl_speed\":\"-5.2 Hz\",\"hole_radius\":\"104.7 mm\",\"bit_radius\":\"100 mm\","
			     "\"cutters\":[{\"radius\":\"81.2 mm\",\"phase\":\"35 deg\"},{\"radius\":\"0 m\"}],"
			     "\"duration\":\"0.5 s\",\"points\":101}}",
			     NULL, NULL);
	if (!r)
		return;
	const json_t *paths = json_object_get(r, "paths"), *p0 = json_array_get(paths, 0);
	CHECK(json_array_size(paths) == 2 && json_array_size(json_object_get(p0, "x_m")) == 101 &&
		  json_array_size(json_object_get(p0, "y_m")) == 101,
	      "kinematics: 2 paths of 101 samples");
	CHECK_REL(num_at(p0, "cutter_radius_m", NULL), rc, 1e-12, "kinematics: paths[0].cutter_radius_m");
	/* hole lobes |W/w - 1| = 5.2/1.3 + 1 = 5 */
	CHECK_REL(num_at(r, "hole_lobes", NULL), 5.0, 1e-12, "kinematics: hole_lobes eq. 5.9");
	double worst = 0;
	for (int i = 0; i < 101; i++) {
		double t = 0.5 * i / 100.0;
		double X = dR * cos(W * t) + rc * cos(th + w * t), Y = dR * sin(W * t) + rc * sin(th + w * t);
		worst = fmax(worst, fabs(json_number_value(json_array_get(json_object_get(p0, "x_m"), i)) - X));
		worst = fmax(worst, fabs(json_number_value(json_array_get(json_object_get(p0, "y_m"), i)) - Y));
	}
	/* inputs pass through 12-digit canonical rounding: 1e-12 of 0.09 m */
	CHECK(worst < 1e-12, "kinematics: x_m, y_m follow eq. 5.1 (worst %.1e m)", worst);
	/* the centre cutter follows the whirl circle of radius R_h - R_b */
	const json_t *p1 = json_array_get(paths, 1);
	double rmax = 0;
	for (int i = 0; i < 101; i++)
		rmax = fmax(rmax, fabs(hypot(json_number_value(json_array_get(json_object_get(p1, "x_m"), i)),
					     json_number_value(json_array_get(json_object_get(p1, "y_m"), i))) -
				       dR));
	CHECK(rmax < 1e-12, "kinematics: the centre cutter runs on the whirl circle (%.1e m)", rmax);
	char *text = json_dumps(r, JSON_COMPACT), *csv = NULL;
	api_error err = {0};
	int rc2 = api_result_csv("whirl.kinematics", text, &csv, &err);
	CHECK(rc2 == 0 && csv_lines(csv, "cutter,cutter_radius_m,time_s,x_m,y_m") == 203,
	      "kinematics: CSV of 2 x 101 rows under its header");
	free(text);
	free(csv);
	json_decref(r);
}

/* ---- whirl.fem ------------------------------------------------------------------------------ */

#define FEM_MODEL                                                                                    \
	"\"model\":{\"material\":{\"youngs_modulus\":\"210 GPa\",\"shear_modulus\":\"81 GPa\","        \
	"\"density\":\"7800 kg/m3\",\"poisson_ratio\":0.3,\"shear_coefficient\":0.5},"                 \
	"\"sections\":[{\"name\":\"collars\",\"length\":\"9 m\",\"outer_diameter\":\"8 in\","          \
	"\"inner_diameter\":\"2.8125 in\"}],\"components\":[{\"type\":\"stabilizer\",\"at\":\"6 m\","  \
	"\"stiffness\":\"rigid\"}],\"top\":{\"lateral\":{\"boundary\":\"clamped\"}},"                  \
	"\"bit\":{\"lateral\":\"free\"}}"

/* params of whirl.fem with the contact object's members and the rest given */
static const char *fem_body(const char *contact, const char *rest)
{
	return body("{\"kind\":\"whirl.fem\"," FEM_MODEL ",\"params\":{\"rotation_speed\":\"3 Hz\","
		    "\"contact\":{%s},\"side_force\":{\"amplitude\":\"3000 N\"},%s}}",
		    contact, rest);
}

#define CONTACT_OK "\"clearance\":\"1 mm\",\"wall_stiffness\":\"5e7 N/m\",\"friction\":0.6,\"disk_radius\":\"100 mm\""

static void fem_case(void)
{
	/* a short run on a coarse mesh: the binding fields and the table, not the physics
	 * (tests/engine/test_fem3d.c shows that) */
	api_job_spec spec = {0};
	json_t *r = run_body("whirl.fem", fem_body(CONTACT_OK, "\"duration\":\"0.6 s\",\"output_points\":301,"
							       "\"mesh\":{\"max_element_length\":\"1 m\"}"),
			     &spec, NULL);
	if (!r) {
		api_job_spec_free(&spec);
		return;
	}
	const json_t *s = json_object_get(r, "simulation");
	const char *reg = str_at(r, "simulation", "regime");
	CHECK(!strcmp(reg, "forward_synchronous") || !strcmp(reg, "forward") || !strcmp(reg, "backward") ||
		  !strcmp(reg, "none"),
	      "whirl.fem: simulation.regime is one of DESIGN 5.4 (%s)", reg);
	CHECK(isfinite(num_at(s, "whirl_speed_hz", NULL)) && num_at(s, "whirl_radius_m", NULL) >= 0 &&
		  json_is_boolean(json_object_get(s, "contact")),
	      "whirl.fem: simulation.whirl_speed_hz, whirl_radius_m, contact");
	size_t n = json_array_size(json_object_get(s, "time_s"));
	CHECK(n >= 301 && json_array_size(json_object_get(s, "x_m")) == n &&
		  json_array_size(json_object_get(s, "y_m")) == n &&
		  fabs(json_number_value(json_array_get(json_object_get(s, "time_s"), n - 1)) - 0.6) < 1e-9,
	      "whirl.fem: time_s, x_m, y_m of at least the 301 asked samples to 0.6 s");
	/* the contact node is the bit (default "at"), 9 m from the top */
	CHECK_REL(num_at(r, "fem", "contact_at_m"), 9.0, 1e-12, "whirl.fem: contact at the bit by default");
	/* defaults filled in the canonical request */
	json_t *canon = json_loads(spec.canonical, 0, NULL);
	const json_t *cp = json_object_get(canon, "params");
	CHECK(!strcmp(str_at(cp, "contact", "at"), "bit") &&
		  num_at(json_object_get(cp, "side_force"), "frequency", NULL) == 3.0 &&
		  num_at(cp, "hht_alpha", NULL) == 0.1,
	      "whirl.fem: canonical params carry the defaults (at bit, side force at the rotation, alpha 0.1)");
	json_decref(canon);
	char *text = json_dumps(r, JSON_COMPACT), *csv = NULL;
	api_error err = {0};
	int rc = api_result_csv("whirl.fem", text, &csv, &err);
	CHECK(rc == 0 && csv_lines(csv, "time_s,x_m,y_m,r_m,contact_force_n") == (long)n + 1,
	      "whirl.fem: CSV of %zu rows under its header", n);
	free(text);
	free(csv);
	json_decref(r);
	api_job_spec_free(&spec);
}

/* ---- bad input: 422 before anything runs ------------------------------------------------- */

static void fem_errors(void)
{
	const char *ok_rest = "\"duration\":\"4 s\"";
	api_job_spec spec = {0};
	api_error err = {0};
	const char *b = fem_body(CONTACT_OK, ok_rest);
	int rc = api_job_prepare(b, strlen(b), &spec, &err);
	CHECK(rc == 0, "whirl.fem: the reference request validates (%s)", rc ? err.message : "");
	if (rc == 0)
		api_job_spec_free(&spec);

	/* a contact point on the string, in other units: canonical SI metres */
	b = fem_body("\"at\":\"24.6063 ft\"," CONTACT_OK, ok_rest);
	rc = api_job_prepare(b, strlen(b), &spec, &err);
	json_t *cj = rc == 0 ? json_loads(spec.canonical, 0, NULL) : NULL;
	double at = num_at(json_object_get(json_object_get(cj, "params"), "contact"), "at", NULL);
	/* 24.6063 ft = 7.50000024 m, kept to 12 digits */
	CHECK(rc == 0 && fabs(at - 24.6063 * 0.3048) < 1e-9,
	      "whirl.fem contact at 24.6063 ft: canonical %.9g m (%s)", at, rc ? err.message : "ok");
	json_decref(cj);
	if (rc == 0)
		api_job_spec_free(&spec);

	expect_error("whirl.fem clearance 0",
		     fem_body("\"clearance\":\"0 mm\",\"wall_stiffness\":\"5e7 N/m\",\"friction\":0.6,"
			      "\"disk_radius\":\"100 mm\"",
			      ok_rest),
		     422, "invalid_value", "params.contact.clearance");
	expect_error("whirl.fem clearance -1 mm",
		     fem_body("\"clearance\":\"-1 mm\",\"wall_stiffness\":\"5e7 N/m\",\"friction\":0.6,"
			      "\"disk_radius\":\"100 mm\"",
			      ok_rest),
		     422, "invalid_value", "params.contact.clearance");
	expect_error("whirl.fem contact 12 m down a 9 m string",
		     fem_body("\"at\":\"12 m\"," CONTACT_OK, ok_rest), 422, "invalid_value", "params.contact.at");
	expect_error("whirl.fem contact 9.001 m down a 9 m string",
		     fem_body("\"at\":\"9001 mm\"," CONTACT_OK, ok_rest), 422, "invalid_value", "params.contact.at");
	expect_error("whirl.fem contact above the top", fem_body("\"at\":\"-0.5 m\"," CONTACT_OK, ok_rest), 422,
		     "invalid_value", "params.contact.at");
	expect_error("whirl.fem contact at \"top\"", fem_body("\"at\":\"top\"," CONTACT_OK, ok_rest), 422,
		     "invalid_value", "params.contact.at");
	expect_error("whirl.fem duration past the cap", fem_body(CONTACT_OK, "\"duration\":\"601 s\""), 422,
		     "limit_exceeded", "params.duration");
	expect_error("whirl.fem duration 0", fem_body(CONTACT_OK, "\"duration\":\"0 s\""), 422, "invalid_value",
		     "params.duration");
	/* too many steps: a 1 m collar clamped at the top against a 1e12 N/m wall at its tip has
	 * its first bending mode in contact near the clamped-pinned 687 Hz (15.42/3.52 times
	 * the 157 Hz cantilever): steps of 1/20 of that period over 600 s are 8e6, past the
	 * 4e6 limit, while the cost estimate (which does not see the bending mode) passes */
	expect_error("whirl.fem: a duration needing more steps than the limit",
		     "{\"kind\":\"whirl.fem\",\"model\":{\"material\":{\"youngs_modulus\":\"210 GPa\","
		     "\"shear_modulus\":\"81 GPa\",\"density\":\"7800 kg/m3\",\"poisson_ratio\":0.3,"
		     "\"shear_coefficient\":0.5},\"sections\":[{\"name\":\"c\",\"length\":\"1 m\","
		     "\"outer_diameter\":\"8 in\",\"inner_diameter\":\"2.8125 in\"}],\"top\":{\"lateral\":"
		     "{\"boundary\":\"clamped\"}},\"bit\":{\"lateral\":\"free\"}},\"params\":{\"rotation_speed\":"
		     "\"3 Hz\",\"contact\":{\"clearance\":\"1 mm\",\"wall_stiffness\":\"1e12 N/m\","
		     "\"friction\":0.6,\"disk_radius\":\"100 mm\"},\"duration\":\"600 s\"}}",
		     422, "too_costly", "params.duration");
	/* the same with a soft wall is a valid (if long) job: the steps follow the mode */
	b = "{\"kind\":\"whirl.fem\",\"model\":{\"material\":{\"youngs_modulus\":\"210 GPa\","
	    "\"shear_modulus\":\"81 GPa\",\"density\":\"7800 kg/m3\",\"poisson_ratio\":0.3,"
	    "\"shear_coefficient\":0.5},\"sections\":[{\"name\":\"c\",\"length\":\"1 m\","
	    "\"outer_diameter\":\"8 in\",\"inner_diameter\":\"2.8125 in\"}],\"top\":{\"lateral\":"
	    "{\"boundary\":\"clamped\"}},\"bit\":{\"lateral\":\"free\"}},\"params\":{\"rotation_speed\":"
	    "\"3 Hz\",\"contact\":{\"clearance\":\"1 mm\",\"wall_stiffness\":\"1e5 N/m\","
	    "\"friction\":0.6,\"disk_radius\":\"100 mm\"},\"duration\":\"60 s\"}}";
	rc = api_job_prepare(b, strlen(b), &spec, &err);
	CHECK(rc == 0, "whirl.fem: the short collar against a soft wall for 60 s validates (%s)",
	      rc ? err.message : "");
	if (rc == 0)
		api_job_spec_free(&spec);
	expect_error("whirl.fem rotation 0", body("{\"kind\":\"whirl.fem\"," FEM_MODEL ",\"params\":{"
						  "\"rotation_speed\":0,\"contact\":{" CONTACT_OK "},"
						  "\"duration\":\"4 s\"}}"),
		     422, "invalid_value", "params.rotation_speed");
	expect_error("whirl.fem contact missing",
		     body("{\"kind\":\"whirl.fem\"," FEM_MODEL ",\"params\":{\"rotation_speed\":\"3 Hz\","
			  "\"duration\":\"4 s\"}}"),
		     422, "missing_field", "params.contact");
	expect_error("whirl.fem unknown contact field", fem_body(CONTACT_OK ",\"radius\":\"1 m\"", ok_rest), 422,
		     "unknown_field", "params.contact.radius");
	expect_error("whirl.fem wall stiffness in kg",
		     fem_body("\"clearance\":\"1 mm\",\"wall_stiffness\":\"5 kg\",\"friction\":0.6,"
			      "\"disk_radius\":\"100 mm\"",
			      ok_rest),
		     422, "wrong_dimension", "params.contact.wall_stiffness");
	expect_error("whirl.fem negative friction",
		     fem_body("\"clearance\":\"1 mm\",\"wall_stiffness\":\"5e7 N/m\",\"friction\":-0.1,"
			      "\"disk_radius\":\"100 mm\"",
			      ok_rest),
		     422, "invalid_value", "params.contact.friction");
	expect_error("whirl.fem hht_alpha 0.5", fem_body(CONTACT_OK, "\"duration\":\"4 s\",\"hht_alpha\":0.5"), 422,
		     "limit_exceeded", "params.hht_alpha");
	expect_error("whirl.fem without a model",
		     "{\"kind\":\"whirl.fem\",\"params\":{\"rotation_speed\":\"3 Hz\",\"contact\":{" CONTACT_OK
		     "},\"duration\":\"4 s\"}}",
		     422, "missing_field", "model");
}

#define LUMPED_OK                                                                                    \
	"\"mass\":\"1095 kg\",\"stiffness\":\"213124.5 N/m\",\"bit_radius\":\"100 mm\","               \
	"\"friction\":0.3,\"rotation_speed\":\"0.4 Hz\",\"unbalance_force\":\"1000 N\""

static void lumped_errors(void)
{
	/* RKF45 is held by its stability limit near the contact frequency: a 1e12 N/m wall gives
	 * omega2 = 3e4 rad/s, and an hour of it needs ~4e7 steps, past the 2e7 limit */
	expect_error("whirl.lumped: a duration needing more steps than the limit",
		     "{\"kind\":\"whirl.lumped\",\"params\":{" LUMPED_OK ",\"contact_stiffness\":\"1e12 N/m\","
		     "\"clearance\":\"5 mm\",\"duration\":\"3600 s\"}}",
		     422, "too_costly", "params.duration");
	expect_error("whirl.lumped duration in hours (not a unit of the api)",
		     "{\"kind\":\"whirl.lumped\",\"params\":{" LUMPED_OK ",\"contact_stiffness\":\"1e7 N/m\","
		     "\"clearance\":\"5 mm\",\"duration\":\"2 h\"}}",
		     422, "unknown_unit", "params.duration");
	expect_error("whirl.lumped duration 61 min, past the 3600 s cap",
		     "{\"kind\":\"whirl.lumped\",\"params\":{" LUMPED_OK ",\"contact_stiffness\":\"1e7 N/m\","
		     "\"clearance\":\"5 mm\",\"duration\":\"61 min\"}}",
		     422, "limit_exceeded", "params.duration");
	expect_error("whirl.lumped negative clearance",
		     "{\"kind\":\"whirl.lumped\",\"params\":{" LUMPED_OK ",\"contact_stiffness\":\"1e7 N/m\","
		     "\"clearance\":\"-5 mm\"}}",
		     422, "invalid_value", "params.clearance");
	expect_error("whirl.lumped zero contact stiffness",
		     "{\"kind\":\"whirl.lumped\",\"params\":{" LUMPED_OK ",\"contact_stiffness\":0,"
		     "\"clearance\":\"5 mm\"}}",
		     422, "invalid_value", "params.contact_stiffness");
	expect_error("whirl.lumped mass missing",
		     "{\"kind\":\"whirl.lumped\",\"params\":{\"stiffness\":\"213124.5 N/m\",\"bit_radius\":"
		     "\"100 mm\",\"friction\":0.3,\"rotation_speed\":\"0.4 Hz\",\"unbalance_force\":\"1000 N\","
		     "\"contact_stiffness\":\"1e7 N/m\",\"clearance\":\"5 mm\"}}",
		     422, "missing_field", "params.mass");
	expect_error("whirl.lumped friction 3",
		     "{\"kind\":\"whirl.lumped\",\"params\":{\"mass\":\"1095 kg\",\"stiffness\":\"213124.5 N/m\","
		     "\"bit_radius\":\"100 mm\",\"friction\":3,\"rotation_speed\":\"0.4 Hz\",\"unbalance_force\":"
		     "\"1000 N\",\"contact_stiffness\":\"1e7 N/m\",\"clearance\":\"5 mm\"}}",
		     422, "limit_exceeded", "params.friction");
	expect_error("whirl.lumped rotation in N",
		     "{\"kind\":\"whirl.lumped\",\"params\":{\"mass\":\"1095 kg\",\"stiffness\":\"213124.5 N/m\","
		     "\"bit_radius\":\"100 mm\",\"friction\":0.3,\"rotation_speed\":\"4 N\",\"unbalance_force\":"
		     "\"1000 N\",\"contact_stiffness\":\"1e7 N/m\",\"clearance\":\"5 mm\"}}",
		     422, "wrong_dimension", "params.rotation_speed");
	expect_error("whirl.lumped one output point",
		     "{\"kind\":\"whirl.lumped\",\"params\":{" LUMPED_OK ",\"contact_stiffness\":\"1e7 N/m\","
		     "\"clearance\":\"5 mm\",\"output_points\":1}}",
		     422, "invalid_value", "params.output_points");
	expect_error("whirl.lumped sweep of an unknown parameter",
		     "{\"kind\":\"whirl.lumped\",\"params\":{" LUMPED_OK ",\"contact_stiffness\":\"1e7 N/m\","
		     "\"clearance\":\"5 mm\",\"sweep\":{\"parameter\":\"mass\",\"values\":[1]}}}",
		     422, "invalid_value", "params.sweep.parameter");
	expect_error("whirl.lumped critical friction bracket upside down",
		     "{\"kind\":\"whirl.lumped\",\"params\":{" LUMPED_OK ",\"contact_stiffness\":\"1e7 N/m\","
		     "\"clearance\":\"5 mm\",\"critical_friction\":{\"min\":0.4,\"max\":0.2}}}",
		     422, "invalid_value", "params.critical_friction.max");
	expect_error("whirl.lumped unknown field",
		     "{\"kind\":\"whirl.lumped\",\"params\":{" LUMPED_OK ",\"contact_stiffness\":\"1e7 N/m\","
		     "\"clearance\":\"5 mm\",\"gravity\":9.81}}",
		     422, "unknown_field", "params.gravity");
}

static void kinematics_errors(void)
{
	expect_error("whirl.kinematics no cutters",
		     "{\"kind\":\"whirl.kinematics\",\"params\":{\"rotation_speed\":\"1 Hz\",\"whirl_speed\":"
		     "\"-4 Hz\",\"whirl_radius\":\"5 mm\",\"cutters\":[]}}",
		     422, "invalid_value", "params.cutters");
	expect_error("whirl.kinematics hole smaller than the bit",
		     "{\"kind\":\"whirl.kinematics\",\"params\":{\"rotation_speed\":\"1 Hz\",\"whirl_speed\":"
		     "\"-4 Hz\",\"hole_radius\":\"95 mm\",\"bit_radius\":\"100 mm\",\"cutters\":[{\"radius\":"
		     "\"50 mm\"}]}}",
		     422, "invalid_value", "params.hole_radius");
	expect_error("whirl.kinematics hole radius without the bit's",
		     "{\"kind\":\"whirl.kinematics\",\"params\":{\"rotation_speed\":\"1 Hz\",\"whirl_speed\":"
		     "\"-4 Hz\",\"hole_radius\":\"105 mm\",\"cutters\":[{\"radius\":\"50 mm\"}]}}",
		     422, "missing_field", "params.bit_radius");
	expect_error("whirl.kinematics whirl radius and hole radius",
		     "{\"kind\":\"whirl.kinematics\",\"params\":{\"rotation_speed\":\"1 Hz\",\"whirl_speed\":"
		     "\"-4 Hz\",\"whirl_radius\":\"5 mm\",\"hole_radius\":\"105 mm\",\"bit_radius\":\"100 mm\","
		     "\"cutters\":[{\"radius\":\"50 mm\"}]}}",
		     422, "invalid_value", "params.hole_radius");
	expect_error("whirl.kinematics no whirl radius",
		     "{\"kind\":\"whirl.kinematics\",\"params\":{\"rotation_speed\":\"1 Hz\",\"whirl_speed\":"
		     "\"-4 Hz\",\"cutters\":[{\"radius\":\"50 mm\"}]}}",
		     422, "missing_field", "params.whirl_radius");
	expect_error("whirl.kinematics negative cutter radius",
		     "{\"kind\":\"whirl.kinematics\",\"params\":{\"rotation_speed\":\"1 Hz\",\"whirl_speed\":"
		     "\"-4 Hz\",\"whirl_radius\":\"5 mm\",\"cutters\":[{\"radius\":\"50 mm\"},{\"radius\":"
		     "\"-1 mm\"}]}}",
		     422, "invalid_value", "params.cutters[1].radius");
	expect_error("whirl.kinematics rotation -1 Hz",
		     "{\"kind\":\"whirl.kinematics\",\"params\":{\"rotation_speed\":\"-1 Hz\",\"whirl_speed\":"
		     "\"-4 Hz\",\"whirl_radius\":\"5 mm\",\"cutters\":[{\"radius\":\"50 mm\"}]}}",
		     422, "invalid_value", "params.rotation_speed");
	expect_error("whirl.kinematics 52 cutters x 1000 points",
		     body("{\"kind\":\"whirl.kinematics\",\"params\":{\"rotation_speed\":\"1 Hz\",\"whirl_speed\":"
			  "\"-4 Hz\",\"whirl_radius\":\"5 mm\",\"points\":1000,\"cutters\":[%s{\"radius\":0.05}]}}",
			  "{\"radius\":0.05},{\"radius\":0.05},{\"radius\":0.05},{\"radius\":0.05},"
			  "{\"radius\":0.05},{\"radius\":0.05},{\"radius\":0.05},{\"radius\":0.05},"
			  "{\"radius\":0.05},{\"radius\":0.05},{\"radius\":0.05},{\"radius\":0.05},"
			  "{\"radius\":0.05},{\"radius\":0.05},{\"radius\":0.05},{\"radius\":0.05},"
			  "{\"radius\":0.05},{\"radius\":0.05},{\"radius\":0.05},{\"radius\":0.05},"
			  "{\"radius\":0.05},{\"radius\":0.05},{\"radius\":0.05},{\"radius\":0.05},"
			  "{\"radius\":0.05},{\"radius\":0.05},{\"radius\":0.05},{\"radius\":0.05},"
			  "{\"radius\":0.05},{\"radius\":0.05},{\"radius\":0.05},{\"radius\":0.05},"
			  "{\"radius\":0.05},{\"radius\":0.05},{\"radius\":0.05},{\"radius\":0.05},"
			  "{\"radius\":0.05},{\"radius\":0.05},{\"radius\":0.05},{\"radius\":0.05},"
			  "{\"radius\":0.05},{\"radius\":0.05},{\"radius\":0.05},{\"radius\":0.05},"
			  "{\"radius\":0.05},{\"radius\":0.05},{\"radius\":0.05},{\"radius\":0.05},"
			  "{\"radius\":0.05},{\"radius\":0.05},{\"radius\":0.05},"),
		     422, "limit_exceeded", "params.points");
	expect_error("whirl.kinematics with a model",
		     "{\"kind\":\"whirl.kinematics\"," FEM_MODEL ",\"params\":{\"rotation_speed\":\"1 Hz\","
		     "\"whirl_speed\":\"-4 Hz\",\"whirl_radius\":\"5 mm\",\"cutters\":[{\"radius\":\"50 mm\"}]}}",
		     422, "unknown_field", "model");
}

int main(void)
{
	lumped_case();
	kinematics_case();
	fem_case();
	fem_errors();
	lumped_errors();
	kinematics_errors();
	return check_done();
}
