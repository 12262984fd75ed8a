/* tests/api/test_modal.c: kinds modal.axial and modal.torsional end to end through the api
 * (prepare, run, csv) on the thesis cases of tests/cases, and the run-time errors. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "api_int.h"
#include "check.h"

/* Independent reference: the Table 3.1 string by closed-form transfer matrices of uniform
 * bars (state [u, N]: u(L) = cos kL u0 + sin kL/(S k) N0, N(L) = -S k sin kL u0 + cos kL N0,
 * k = w/c, S = EA or GJ), top mass (inertia) on a spring, free bit: the roots of N(L; w),
 * bracketed on a grid of 20000 steps per band and bisected to machine precision. A different
 * method from the engine's condensed dynamic stiffness with Wittrick-Williams counting. */
static double tm_end_force(double w, int torsional)
{
	static const double sec[7][3] = {{5, 12, 2.8}, {5, 8, 2.8},  {200, 5, 2.8}, {200, 6, 2.8},
					 {50, 8, 2.8}, {40, 9, 2.8}, {30, 11, 2.8}};
	const double E = 210e9, G = 81e9, rho = 7800, in = 0.0254;
	double u = 1, N = torsional ? 400 - 2000 * w * w : 1e7 - 23765 * w * w;
	for (int i = 0; i < 7; i++) {
		double D = sec[i][1] * in, d = sec[i][2] * in, L = sec[i][0];
		double S =
		    torsional ? G * M_PI / 32 * (pow(D, 4) - pow(d, 4)) : E * M_PI / 4 * (D * D - d * d);
		double k = w / sqrt((torsional ? G : E) / rho);
		double u1 = cos(k * L) * u + sin(k * L) / (S * k) * N;
		N = -S * k * sin(k * L) * u + cos(k * L) * N;
		u = u1;
	}
	return N;
}

static int tm_roots(int torsional, double fmax, double *f, int nmax)
{
	int n = 0;
	double w0 = 1e-6, v0 = tm_end_force(w0, torsional);
	for (int i = 1; i <= 20000 && n < nmax; i++) {
		double w1 = 2 * M_PI * fmax * i / 20000, v1 = tm_end_force(w1, torsional);
		if (v0 * v1 < 0) {
			double a = w0, b = w1;
			for (int it = 0; it < 200 && b - a > 1e-15 * b; it++) {
				double m = 0.5 * (a + b);
				if (tm_end_force(a, torsional) * tm_end_force(m, torsional) <= 0)
					b = m;
				else
					a = m;
			}
			f[n++] = 0.5 * (a + b) / (2 * M_PI);
		}
		w0 = w1;
		v0 = v1;
	}
	return n;
}

static json_t *load_case(const char *file)
{
	const char *cd = getenv("DRILLDYN_CASES");
	char path[1024];
	snprintf(path, sizeof path, "%s/%s", cd ? cd : DRILLDYN_TEST_CASES, file);
	json_t *c = json_load_file(path, 0, NULL);
	CHECK(c != NULL, "case %s loads (set DRILLDYN_CASES)", path);
	return c;
}

/* prepare + run; returns the parsed result (new reference) or NULL. */
static json_t *run(const char *body, api_job_spec *spec, const char *name)
{
	api_error err;
	char *res = NULL;
	json_t *j = NULL;
	if (api_job_prepare(body, strlen(body), spec, &err) != 0) {
		CHECK(0, "%s: prepared (%s: %s)", name, err.code, err.message);
		return NULL;
	}
	double t0 = eng_now();
	int rc = api_job_run(spec->canonical, "/nonexistent", NULL, &res, &err);
	CHECK(rc == 0 && res, "%s: runs in %.3f s (estimated %.3f s) %s", name, eng_now() - t0, spec->cost,
	      rc ? err.message : "");
	if (res)
		j = json_loads(res, JSON_REJECT_DUPLICATES, NULL);
	free(res);
	return j;
}

int main(void)
{
	api_job_spec spec;
	json_t *c, *r;

	/* Table 3.2, IDSM column with the printed-digits typo of mode 5 corrected (see the
	 * case note): relative tolerance 1e-3 as the case states (3 to 5 printed digits). */
	if ((c = load_case("axial-string-table-3-1.json"))) {
		char *body = json_dumps(json_object_get(c, "request"), JSON_COMPACT);
		json_t *want = json_object_get(json_object_get(c, "expected"), "frequency_hz");
		if ((r = run(body, &spec, "axial Table 3.1"))) {
			json_t *modes = json_object_get(r, "modes");
			CHECK(json_array_size(modes) == json_array_size(want), "axial: %zu modes below 30 Hz",
			      json_array_size(modes));
			for (size_t i = 0; i < json_array_size(want) && i < json_array_size(modes); i++) {
				json_t *m = json_array_get(modes, i);
				char name[96];
				snprintf(name, sizeof name, "axial mode %zu frequency_hz", i + 1);
				CHECK_REL(json_number_value(json_object_get(m, "frequency_hz")),
					  json_number_value(json_array_get(want, i)), 1e-3, name);
				/* and the independent transfer-matrix roots, both exact (see tm_roots) */
				double ref[8];
				int nref = tm_roots(0, 30.0, ref, 8);
				snprintf(name, sizeof name, "axial mode %zu vs independent transfer matrices",
					 i + 1);
				CHECK_REL(json_number_value(json_object_get(m, "frequency_hz")),
					  i < (size_t)nref ? ref[i] : NAN, 1e-8, name);
				double mm = json_number_value(json_object_get(m, "modal_mass"));
				double mk = json_number_value(json_object_get(m, "modal_stiffness"));
				double w = 2 * M_PI * json_number_value(json_object_get(m, "frequency_hz"));
				/* eq. 2.14c: K = w^2 M, to the printing precision of the result (12 digits)
				 */
				CHECK(mm > 0 && fabs(mk - w * w * mm) <= 1e-9 * mk,
				      "axial mode %zu: modal_stiffness = w^2 modal_mass", i + 1);
				json_t *shape = json_object_get(m, "shape");
				json_t *at = json_object_get(shape, "at_m"),
				       *val = json_object_get(shape, "value");
				double vmax = 0;
				for (size_t k = 0; k < json_array_size(val); k++)
					vmax = fmax(vmax, fabs(json_number_value(json_array_get(val, k))));
				CHECK(json_array_size(at) == 201 && json_array_size(val) == 201 &&
					  json_number_value(json_array_get(at, 0)) == 0 &&
					  fabs(json_number_value(json_array_get(at, 200)) - 530) < 1e-9 &&
					  vmax <= 1 + 1e-9 && vmax > 0.995,
				      /* normalised by the exact peak, which may lie between samples: 201
				       * points of a mode with at most 7 half waves come within
				       * cos(7 pi / 400) = 0.9985 of it */
				      "axial mode %zu: 201 shape points from 0 to 530 m, max |value| ~1",
				      i + 1);
			}
			CHECK(strcmp(json_string_value(json_object_get(r, "field")), "axial") == 0 &&
				  json_number_value(json_object_get(r, "max_frequency_hz")) == 30 &&
				  json_integer_value(json_object_get(r, "count_below_max")) == 7 &&
				  json_is_false(json_object_get(r, "truncated")) &&
				  strcmp(json_string_value(
					     json_object_get(json_object_get(r, "units"), "modal_mass")),
					 "kg") == 0 &&
				  strcmp(json_string_value(json_object_get(r, "kind")), "modal.axial") == 0,
			      "axial: field, band, count, truncated, units, kind");
			/* the CSV table: header and one row per mode */
			char *res = json_dumps(r, JSON_COMPACT), *csv = NULL;
			api_error err;
			int rc = api_result_csv("modal.axial", res, &csv, &err);
			int lines = 0;
			for (char *p = csv; p && *p; p++)
				lines += *p == '\n';
			CHECK(rc == 0 &&
				  strncmp(csv, "index,frequency_hz,modal_mass,modal_stiffness\n", 46) == 0 &&
				  lines == 8 && strstr(csv, "\n1,1.19"),
			      "axial csv: header + 7 rows");
			free(csv);
			free(res);
			json_decref(r);
			api_job_spec_free(&spec);
		}
		/* asking for fewer modes than lie below max_frequency: truncated */
		json_t *req = json_deep_copy(json_object_get(c, "request"));
		json_object_set_new(json_object_get(req, "params"), "modes", json_integer(3));
		free(body);
		body = json_dumps(req, JSON_COMPACT);
		if ((r = run(body, &spec, "axial, 3 modes of 7"))) {
			CHECK(json_array_size(json_object_get(r, "modes")) == 3 &&
				  json_is_true(json_object_get(r, "truncated")) &&
				  json_integer_value(json_object_get(r, "count_below_max")) == 7,
			      "3 modes asked, 7 below 30 Hz: truncated");
			json_decref(r);
			api_job_spec_free(&spec);
		}
		json_decref(req);
		free(body);
		json_decref(c);
	}

	/* torsional: the case says the exact values lie just below the thesis' 40-element FEM
	 * column and above its IDSM column (which is ~3 % low from mode 2 on); mode 1 (0.0645
	 * Hz, the rotary table on its spring) is printed in both columns: 0.5 % there. */
	if ((c = load_case("torsional-string-table-3-1.json"))) {
		char *body = json_dumps(json_object_get(c, "request"), JSON_COMPACT);
		json_t *ex = json_object_get(c, "expected");
		json_t *idsm = json_object_get(ex, "thesis_idsm"),
		       *fem = json_object_get(ex, "thesis_fem_40_elements");
		if ((r = run(body, &spec, "torsional Table 3.1"))) {
			json_t *modes = json_object_get(r, "modes");
			CHECK(json_array_size(modes) == 7, "torsional: 7 modes below 17 Hz (got %zu)",
			      json_array_size(modes));
			double ref[8];
			int nref = tm_roots(1, 17.0, ref, 8);
			CHECK(nref == 7, "independent transfer matrices: 7 torsional modes below 17 Hz (%d)",
			      nref);
			for (size_t i = 0; i < 7 && i < json_array_size(modes); i++) {
				double f = json_number_value(
				    json_object_get(json_array_get(modes, i), "frequency_hz"));
				char name[80];
				/* both exact: the engine's 1e-10 refinement and 12 printed digits; 1e-8
				 * leaves room for the conditioning of the transfer-matrix product */
				snprintf(name, sizeof name,
					 "torsional mode %zu vs independent transfer matrices", i + 1);
				CHECK_REL(f, ref[i], 1e-8, name);
				/* the thesis columns: within 3.5 %% of the 40-element FEM column (the
				 * case note: its IDSM column is ~3 %% low from mode 2 on) */
				snprintf(name, sizeof name, "torsional mode %zu near the thesis FEM column",
					 i + 1);
				CHECK_REL(f, json_number_value(json_array_get(fem, i)), 0.035, name);
				(void)idsm;
			}
			CHECK(strcmp(json_string_value(
					 json_object_get(json_object_get(r, "units"), "modal_mass")),
				     "kg*m2") == 0 &&
				  strcmp(json_string_value(json_object_get(r, "field")), "torsional") == 0,
			      "torsional: units kg*m2, field");
			json_decref(r);
			api_job_spec_free(&spec);
		}
		free(body);
		json_decref(c);
	}

	/* a uniform free-fixed bar: f_n = (2n-1) c / 4L, c = sqrt(E/rho); with "ignored" */
	{
		const char *b =
		    "{\"kind\":\"modal.axial\",\"model\":{\"material\":{\"youngs_modulus\":"
		    "\"200 GPa\",\"density\":\"7850 kg/m3\"},\"sections\":[{\"length\":\"1234.5 m\","
		    "\"outer_diameter\":\"5 in\",\"inner_diameter\":\"4.276 in\"}],"
		    "\"components\":[{\"type\":\"stabilizer\",\"at\":\"1000 m\",\"stiffness\":\"rigid\"}],"
		    "\"top\":{\"axial\":\"free\",\"lateral\":{\"boundary\":\"clamped\"}},"
		    "\"bit\":{\"axial\":\"fixed\"},\"mud\":{\"density\":\"1.2 g/cm3\"}},"
		    "\"params\":{\"modes\":4,\"shape_points\":11}}";
		if ((r = run(b, &spec, "free-fixed bar"))) {
			double cw = sqrt(200e9 / 7850.0);
			json_t *modes = json_object_get(r, "modes");
			for (int n = 1; n <= 4 && (size_t)n <= json_array_size(modes); n++) {
				char name[96];
				snprintf(name, sizeof name, "free-fixed bar mode %d: (2n-1)c/4L", n);
				/* closed form; the engine refines to 1e-10, printed with 12 digits */
				CHECK_REL(json_number_value(json_object_get(
					      json_array_get(modes, (size_t)n - 1), "frequency_hz")),
					  (2 * n - 1) * cw / (4 * 1234.5), 1e-9, name);
				/* shape cos((2n-1) pi x / 2L) (free top, fixed bit), max |value| 1; sign
				 * free. The modal mass of that shape is rho A L / 2 (eq. 2.14a). */
				json_t *m = json_array_get(modes, (size_t)n - 1);
				json_t *at = json_object_get(json_object_get(m, "shape"), "at_m");
				json_t *val = json_object_get(json_object_get(m, "shape"), "value");
				double sign = json_number_value(json_array_get(val, 0)) < 0 ? -1 : 1, err = 0;
				for (size_t k = 0; k < json_array_size(val); k++) {
					double x = json_number_value(json_array_get(at, k));
					double want = cos((2 * n - 1) * M_PI * x / (2 * 1234.5));
					err = fmax(err, fabs(sign * json_number_value(json_array_get(val, k)) - want));
				}
				/* 1e-8: the shape is exact; what is left is the frequency's 1e-10 */
				CHECK(json_array_size(val) == 11 && err < 1e-8,
				      "free-fixed bar mode %d: shape is cos((2n-1) pi x / 2L) (max error %.2e)", n,
				      err);
				double area = M_PI / 4 * (pow(5 * 0.0254, 2) - pow(4.276 * 0.0254, 2));
				snprintf(name, sizeof name, "free-fixed bar mode %d: modal mass rho A L / 2", n);
				CHECK_REL(json_number_value(json_object_get(m, "modal_mass")),
					  7850.0 * area * 1234.5 / 2, 1e-8, name);
			}
			char *ign = json_dumps(json_object_get(r, "ignored"), JSON_COMPACT);
			CHECK(ign && strstr(ign, "\"model.components[0]\"") && strstr(ign, "\"model.mud\"") &&
				  strstr(ign, "\"model.top.lateral\"") && !strstr(ign, "bit.axial"),
			      "ignored lists the stabilizer, mud and lateral top: %s", ign);
			free(ign);
			json_decref(r);
			api_job_spec_free(&spec);
		}
	}

	/* run-time errors */
	{
		api_error err;
		char *res = NULL;
		volatile int cancel = 1;
		eng_control ctl = {.cancel = &cancel};
		const char *b =
		    "{\"kind\":\"modal.axial\",\"model\":{\"sections\":[{\"length\":\"500 m\","
		    "\"outer_diameter\":\"5 in\"}],\"top\":{\"axial\":\"fixed\"}},\"params\":{\"modes\":3}}";
		if (api_job_prepare(b, strlen(b), &spec, &err) == 0) {
			int rc = api_job_run(spec.canonical, NULL, &ctl, &res, &err);
			CHECK(rc == -1 && strcmp(err.code, "cancelled") == 0 && !res,
			      "a raised cancel flag: cancelled (got %s)", err.code);
			cancel = 0;
			ctl.deadline = eng_now() - 1;
			rc = api_job_run(spec.canonical, NULL, &ctl, &res, &err);
			CHECK(rc == -1 && strcmp(err.code, "timeout") == 0 && !res,
			      "a past deadline: timeout (got %s)", err.code);
			api_job_spec_free(&spec);
		}
		int rc = api_job_run("{\"kind\":\"modal.axial\"", NULL, NULL, &res, &err);
		CHECK(rc == -1 && err.http_status == 400, "a broken canonical request is refused");
		/* a kind that reads uploads, run without an uploads folder */
		json_t *doc = json_loads(api_kinds_json(), 0, NULL), *k;
		size_t i;
		json_array_foreach(json_object_get(doc, "kinds"), i, k)
		{
			if (strcmp(json_string_value(json_object_get(k, "kind")), "identify.whirl") != 0)
				continue;
			char *ex = json_dumps(json_object_get(k, "example"), 0);
			if (api_job_prepare(ex, strlen(ex), &spec, &err) == 0) {
				rc = api_job_run(spec.canonical, NULL, NULL, &res, &err);
				CHECK(rc == -1 && strstr(err.message, "uploads") && !res,
				      "identify.whirl without an uploads folder: refused (%s)", err.message);
				api_job_spec_free(&spec);
			}
			free(ex);
		}
		json_decref(doc);
		rc = api_result_csv("modal.nothing", "{}", &res, &err);
		CHECK(rc == -1 && strcmp(err.code, "unknown_kind") == 0, "csv of an unknown kind");
	}
	return check_done();
}
