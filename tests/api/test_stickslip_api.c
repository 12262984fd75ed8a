/* tests/api/test_stickslip_api.c: kind torsional.stick_slip and model.well through the api
 * (prepare, canonical form, run, csv): refusals with their paths, and results against closed
 * forms and against modal.torsional of the same model. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "api_int.h"
#include "check.h"

/* A uniform string of 5 in drill pipe, 1530.7 m, in mud, as JSON text; well and params
 * spliced in by the callers. */
#define PIPE_L	 1530.7
#define PIPE_OD	 (5.0 * 0.0254)
#define PIPE_ID	 (4.276 * 0.0254)
#define STEEL_G	 79.3e9
#define STEEL_RO 7850.0
#define MUD_RO	 1240.0
#define MODEL_HEAD                                                                                           \
	"\"model\":{\"material\":{\"shear_modulus\":\"79.3 GPa\",\"density\":\"7850 kg/m3\"},"               \
	"\"sections\":[{\"length\":\"1530.7 m\",\"outer_diameter\":\"5 in\",\"inner_diameter\":\"4.276 in\"}]," \
	"\"mud\":{\"density\":\"1240 kg/m3\"}"

static char *run_body(const char *body, api_error *err, api_job_spec *spec)
{
	char *res = NULL;
	memset(spec, 0, sizeof *spec);
	if (api_job_prepare(body, strlen(body), spec, err) != 0)
		return NULL;
	if (api_job_run(spec->canonical, "/tmp", NULL, &res, err) != 0)
		res = NULL;
	return res;
}

/* A refusal: 422 with code and path. */
static void refused(const char *name, const char *body, const char *code, const char *path)
{
	api_job_spec s;
	api_error e;
	memset(&e, 0, sizeof e);
	int rc = api_job_prepare(body, strlen(body), &s, &e);
	CHECK(rc == -1 && e.http_status == 422 && strcmp(e.code, code) == 0 && strcmp(e.path, path) == 0,
	      "%s: 422 %s at %s (got %d %s at %s: %s)", name, code, path, rc ? e.http_status : 0, e.code, e.path,
	      e.message);
	if (rc == 0)
		api_job_spec_free(&s);
}

#define OFF_PARAMS                                                                                           \
	"\"params\":{\"friction\":{\"static\":0.3,\"dynamic\":0.2},\"top_drive\":{\"inertia\":\"2900 kg*m2\"," \
	"\"rpm\":\"60 rpm\",\"controller\":{\"kp\":38000,\"ki\":100000}},\"duration\":\"2 s\",\"tolerance\":0.02}"

static void test_refusals(void)
{
	char b[4096];
	/* the survey */
	snprintf(b, sizeof b,
		 "{\"kind\":\"torsional.stick_slip\"," MODEL_HEAD ",\"well\":{\"survey\":[{\"md\":0,\"inclination\":0},"
		 "{\"md\":\"500 m\",\"inclination\":\"10 deg\"},{\"md\":\"400 m\",\"inclination\":\"20 deg\"}]}}," OFF_PARAMS
		 "}");
	refused("survey not increasing in depth", b, "invalid_value", "model.well.survey[2].md");
	snprintf(b, sizeof b,
		 "{\"kind\":\"torsional.stick_slip\"," MODEL_HEAD ",\"well\":{\"survey\":[{\"md\":0,\"inclination\":0},"
		 "{\"md\":\"500 m\",\"inclination\":\"181 deg\"}]}}," OFF_PARAMS "}");
	refused("inclination above 180 deg", b, "invalid_value", "model.well.survey[1].inclination");
	snprintf(b, sizeof b,
		 "{\"kind\":\"torsional.stick_slip\"," MODEL_HEAD ",\"well\":{\"survey\":[{\"md\":0,\"inclination\":"
		 "\"-1 deg\"}]}}," OFF_PARAMS "}");
	refused("inclination below 0", b, "invalid_value", "model.well.survey[0].inclination");
	snprintf(b, sizeof b,
		 "{\"kind\":\"torsional.stick_slip\"," MODEL_HEAD ",\"well\":{\"survey\":[{\"md\":0,\"inclination\":0,"
		 "\"azimuth\":0},{\"md\":\"500 m\",\"inclination\":\"10 deg\"}]}}," OFF_PARAMS "}");
	refused("azimuth at some stations only", b, "missing_field", "model.well.survey[1].azimuth");
	snprintf(b, sizeof b,
		 "{\"kind\":\"torsional.stick_slip\"," MODEL_HEAD ",\"well\":{\"survey\":[{\"md\":0,\"inclination\":0,"
		 "\"dip\":1}]}}," OFF_PARAMS "}");
	refused("unknown survey key", b, "unknown_field", "model.well.survey[0].dip");
	snprintf(b, sizeof b, "{\"kind\":\"torsional.stick_slip\"," MODEL_HEAD ",\"well\":{\"survey\":[]}}," OFF_PARAMS "}");
	refused("empty survey", b, "invalid_value", "model.well.survey");
	/* friction */
	snprintf(b, sizeof b,
		 "{\"kind\":\"torsional.stick_slip\"," MODEL_HEAD "},\"params\":{\"friction\":{\"static\":-0.1,"
		 "\"dynamic\":0},\"top_drive\":{\"controller\":{\"type\":\"stiff\"},\"rpm\":\"60 rpm\"},\"duration\":1}}");
	refused("negative static friction", b, "invalid_value", "params.friction.static");
	snprintf(b, sizeof b,
		 "{\"kind\":\"torsional.stick_slip\"," MODEL_HEAD "},\"params\":{\"friction\":{\"static\":0.2,"
		 "\"dynamic\":0.25},\"top_drive\":{\"controller\":{\"type\":\"stiff\"},\"rpm\":\"60 rpm\"},\"duration\":1}}");
	refused("dynamic above static friction", b, "invalid_value", "params.friction.dynamic");
	/* the controller: unstable on a rigid string */
	snprintf(b, sizeof b,
		 "{\"kind\":\"torsional.stick_slip\"," MODEL_HEAD "},\"params\":{\"friction\":{\"static\":0.2,"
		 "\"dynamic\":0.1},\"top_drive\":{\"inertia\":500,\"rpm\":\"60 rpm\",\"controller\":{\"kp\":-100,"
		 "\"ki\":100}},\"duration\":1}}");
	refused("PI with kp < 0", b, "invalid_value", "params.top_drive.controller.kp");
	snprintf(b, sizeof b,
		 "{\"kind\":\"torsional.stick_slip\"," MODEL_HEAD "},\"params\":{\"friction\":{\"static\":0.2,"
		 "\"dynamic\":0.1},\"top_drive\":{\"inertia\":500,\"rpm\":\"60 rpm\",\"controller\":{\"kp\":100,"
		 "\"ki\":-1}},\"duration\":1}}");
	refused("PI with ki < 0", b, "invalid_value", "params.top_drive.controller.ki");
	snprintf(b, sizeof b,
		 "{\"kind\":\"torsional.stick_slip\"," MODEL_HEAD "},\"params\":{\"friction\":{\"static\":0.2,"
		 "\"dynamic\":0.1},\"top_drive\":{\"inertia\":500,\"rpm\":\"60 rpm\",\"controller\":{\"kp\":100}},"
		 "\"duration\":1}}");
	refused("PI without ki", b, "missing_field", "params.top_drive.controller.ki");
	snprintf(b, sizeof b,
		 "{\"kind\":\"torsional.stick_slip\"," MODEL_HEAD "},\"params\":{\"friction\":{\"static\":0.2,"
		 "\"dynamic\":0.1},\"top_drive\":{\"inertia\":500,\"rpm\":\"60 rpm\",\"controller\":{\"type\":"
		 "\"stiff\"}},\"duration\":1}}");
	refused("stiff with an inertia", b, "invalid_value", "params.top_drive.inertia");
	/* the bit */
	snprintf(b, sizeof b,
		 "{\"kind\":\"torsional.stick_slip\"," MODEL_HEAD "},\"params\":{\"friction\":{\"static\":0.2,"
		 "\"dynamic\":0.1},\"top_drive\":{\"controller\":{\"type\":\"stiff\"},\"rpm\":\"60 rpm\"},\"bit\":{"
		 "\"mode\":\"on_bottom\",\"wob\":\"100 kN\",\"bit_radius\":\"4.25 in\",\"mu_dynamic\":0.5,"
		 "\"decay_speed\":\"10 rpm\"},\"duration\":1}}");
	refused("stribeck without mu_static", b, "missing_field", "params.bit.mu_static");
	snprintf(b, sizeof b,
		 "{\"kind\":\"torsional.stick_slip\"," MODEL_HEAD "},\"params\":{\"friction\":{\"static\":0.2,"
		 "\"dynamic\":0.1},\"top_drive\":{\"controller\":{\"type\":\"stiff\"},\"rpm\":\"60 rpm\"},\"bit\":{"
		 "\"mode\":\"on_bottom\",\"wob\":\"100 kN\",\"bit_radius\":\"4.25 in\",\"mu_static\":0.4,"
		 "\"mu_dynamic\":0.5,\"decay_speed\":\"10 rpm\"},\"duration\":1}}");
	refused("bit mu_dynamic above mu_static", b, "invalid_value", "params.bit.mu_dynamic");
	snprintf(b, sizeof b,
		 "{\"kind\":\"torsional.stick_slip\"," MODEL_HEAD "},\"params\":{\"friction\":{\"static\":0.2,"
		 "\"dynamic\":0.1},\"top_drive\":{\"controller\":{\"type\":\"stiff\"},\"rpm\":\"60 rpm\"},\"bit\":{"
		 "\"wob\":\"100 kN\"},\"duration\":1}}");
	refused("off-bottom bit with a WOB", b, "invalid_value", "params.bit.wob");
	snprintf(b, sizeof b,
		 "{\"kind\":\"torsional.stick_slip\"," MODEL_HEAD "},\"params\":{\"friction\":{\"static\":0.2,"
		 "\"dynamic\":0.1},\"top_drive\":{\"controller\":{\"type\":\"stiff\"},\"rpm\":\"60 rpm\"},\"bit\":{"
		 "\"mode\":\"on_bottom\",\"law\":\"detournay\",\"wob\":\"100 kN\",\"bit_radius\":\"4.25 in\","
		 "\"epsilon\":\"100 MPa\",\"zeta\":0.6,\"sigma\":\"60 MPa\",\"contact_length\":\"1 mm\",\"rop\":\"20 m/h\","
		 "\"coupled\":1},\"duration\":1}}");
	refused("coupled not a boolean", b, "invalid_value", "params.bit.coupled");
	snprintf(b, sizeof b,
		 "{\"kind\":\"torsional.stick_slip\"," MODEL_HEAD ",\"bit\":{\"torsional\":\"fixed\"}},\"params\":{"
		 "\"friction\":{\"static\":0.2,\"dynamic\":0.1},\"top_drive\":{\"controller\":{\"type\":\"stiff\"},"
		 "\"rpm\":\"60 rpm\"},\"duration\":1}}");
	refused("a fixed bit", b, "invalid_value", "model.bit.torsional");
	snprintf(b, sizeof b,
		 "{\"kind\":\"torsional.stick_slip\"," MODEL_HEAD "},\"params\":{\"friction\":{\"static\":0.2,"
		 "\"dynamic\":0.1},\"top_drive\":{\"controller\":{\"type\":\"stiff\"},\"rpm\":\"60 rpm\"},"
		 "\"duration\":\"7200 s\"}}");
	refused("a duration past the cap", b, "limit_exceeded", "params.duration");
}

/* Canonical form: the fixed point, "180 deg" accepted, a model without a well unchanged. */
static void test_canonical(void)
{
	char b[4096];
	api_job_spec s, s2;
	api_error e;
	snprintf(b, sizeof b,
		 "{\"kind\":\"torsional.stick_slip\"," MODEL_HEAD ",\"well\":{\"survey\":[{\"md\":\"0 ft\",\"inclination\":"
		 "\"0 deg\"},{\"md\":\"1000 m\",\"inclination\":\"180 deg\",\"azimuth\":\"-20 deg\"}]}}," OFF_PARAMS "}");
	refused("azimuth at the last station only", b, "invalid_value", "model.well.survey[1].azimuth");
	snprintf(b, sizeof b,
		 "{\"kind\":\"torsional.stick_slip\"," MODEL_HEAD ",\"well\":{\"survey\":[{\"md\":\"0 ft\",\"inclination\":"
		 "\"0 deg\",\"azimuth\":\"10 deg\"},{\"md\":\"1000 m\",\"inclination\":\"180 deg\",\"azimuth\":\"-20 deg\"}]}},"
		 "\"params\":{\"friction\":{\"static\":0.3,\"dynamic\":0.2},\"top_drive\":{\"inertia\":\"2900 kg*m2\","
		 "\"rpm\":\"60 rpm\",\"controller\":{\"type\":\"soft_torque\"}},\"bit\":{\"mode\":\"on_bottom\","
		 "\"law\":\"detournay\",\"wob\":\"100 kN\",\"bit_radius\":\"4.25 in\",\"epsilon\":\"100 MPa\","
		 "\"zeta\":0.6,\"sigma\":\"60 MPa\",\"contact_length\":\"1 mm\",\"rop\":\"20 m/h\"},\"duration\":\"2 s\"}}");
	int rc = api_job_prepare(b, strlen(b), &s, &e);
	CHECK(rc == 0, "a full request is accepted (%s %s: %s)", rc ? e.code : "", rc ? e.path : "", rc ? e.message : "");
	if (rc)
		return;
	rc = api_job_prepare(s.canonical, strlen(s.canonical), &s2, &e);
	CHECK(rc == 0 && strcmp(s.canonical, s2.canonical) == 0 && strcmp(s.cache_key, s2.cache_key) == 0,
	      "the canonical form re-validates to itself");
	json_t *c = json_loads(s.canonical, 0, NULL);
	const json_t *p = json_object_get(c, "params"), *bit = json_object_get(p, "bit");
	const json_t *st = json_object_get(json_object_get(json_object_get(c, "model"), "well"), "survey");
	CHECK_REL(json_number_value(json_object_get(json_object_get(p, "top_drive"), "rpm")), 60.0, 1e-12,
		  "canonical rpm is rev/min, as every rpm of the api (\"60 rpm\" -> 60)");
	{
		/* a bare rpm is rev/min as everywhere in the api: 60 and "1 Hz" are the request above */
		char b2[4096], *at = strstr(b, "\"rpm\":\"60 rpm\"");
		api_job_spec s3, s4;
		int ok = 0;
		if (at) {
			snprintf(b2, sizeof b2, "%.*s\"rpm\":60%s", (int)(at - b), b, at + strlen("\"rpm\":\"60 rpm\""));
			if (api_job_prepare(b2, strlen(b2), &s3, &e) == 0) {
				snprintf(b2, sizeof b2, "%.*s\"rpm\":\"1 Hz\"%s", (int)(at - b), b,
					 at + strlen("\"rpm\":\"60 rpm\""));
				if (api_job_prepare(b2, strlen(b2), &s4, &e) == 0) {
					ok = strcmp(s3.cache_key, s.cache_key) == 0 && strcmp(s4.cache_key, s.cache_key) == 0;
					api_job_spec_free(&s4);
				}
				api_job_spec_free(&s3);
			}
		}
		CHECK(ok, "top_drive.rpm: a bare 60 and \"1 Hz\" are the same request as \"60 rpm\"");
	}
	CHECK_REL(json_number_value(json_object_get(bit, "rop")), 20.0 / 3600.0, 1e-11, "canonical rop: 20 m/h in m/s");
	CHECK(json_number_value(json_object_get(bit, "gamma")) == 1 && json_integer_value(json_object_get(bit, "blades")) == 1 &&
		  json_is_false(json_object_get(bit, "coupled")) && json_number_value(json_object_get(bit, "mu")) == 0,
	      "detournay defaults filled: gamma 1, blades 1, coupled false, mu 0");
	CHECK(json_is_null(json_object_get(bit, "mu_static")) && json_is_null(json_object_get(bit, "axial_mass")),
	      "keys of other laws are null");
	CHECK(json_is_string(json_object_get(p, "normal_force")) &&
		  strcmp(json_string_value(json_object_get(p, "normal_force")), "soft_string") == 0,
	      "normal_force defaults to soft_string");
	CHECK_REL(json_number_value(json_object_get(p, "output_interval")), 2.0 / 4000, 1e-12,
		  "output_interval defaults to duration / 4000");
	CHECK_REL(json_number_value(json_object_get(json_array_get(st, 1), "inclination")), M_PI, 1e-11,
		  "180 deg is accepted and canonical in rad");
	CHECK_REL(json_number_value(json_object_get(json_array_get(st, 1), "azimuth")), -20 * M_PI / 180, 1e-11,
		  "a negative azimuth is kept");
	json_decref(c);
	api_job_spec_free(&s2);
	api_job_spec_free(&s);
	/* a model without a well has no "well" key: the canonical forms of the other kinds stay */
	snprintf(b, sizeof b, "{\"kind\":\"modal.torsional\"," MODEL_HEAD "}}");
	rc = api_job_prepare(b, strlen(b), &s, &e);
	CHECK(rc == 0 && !strstr(s.canonical, "\"well\""), "no well, no \"well\" in the canonical model");
	if (!rc)
		api_job_spec_free(&s);
}

/* Buoyed weight per metre of the pipe: g A (rho_steel - rho_mud). */
static double pipe_w(void)
{
	return 9.80665 * M_PI / 4 * (PIPE_OD * PIPE_OD - PIPE_ID * PIPE_ID) * (STEEL_RO - MUD_RO);
}

/* A straight inclined well (inclination a from the top): the string lies on the low side
 * with N = w sin a per metre (both normal-force models: no curvature), so
 *   static friction torque  T_s = mu_s w sin a r L,
 *   breakover twist         int_0^L mu_s w sin a r (L - s) / GJ ds = T_s L / (2 GJ),
 *   rotating torque         mu_d w sin a r L (no damping, off bottom).
 * The engine integrates piecewise-constant integrands by the midpoint rule: exact but for
 * round-off; the 1 % of the issue is what is asked, 1e-6 what is checked. */
static void test_statics(void)
{
	const double a = 37.3 * M_PI / 180, mus = 0.31, mud = 0.217, r = PIPE_OD / 2;
	const double GJ = STEEL_G * M_PI / 32 * (pow(PIPE_OD, 4) - pow(PIPE_ID, 4));
	const char *nf[] = {"gravity", "soft_string"};
	for (int k = 0; k < 2; k++) {
		char b[4096];
		api_job_spec s;
		api_error e;
		snprintf(b, sizeof b,
			 "{\"kind\":\"torsional.stick_slip\"," MODEL_HEAD ",\"well\":{\"survey\":[{\"md\":0,"
			 "\"inclination\":\"37.3 deg\"}]}},\"params\":{\"normal_force\":\"%s\",\"friction\":{\"static\":0.31,"
			 "\"dynamic\":0.217},\"top_drive\":{\"controller\":{\"type\":\"stiff\"},\"rpm\":\"80 rpm\"},"
			 "\"duration\":\"1 s\",\"tolerance\":0.02}}",
			 nf[k]);
		char *res = run_body(b, &e, &s);
		CHECK(res != NULL, "%s: an inclined string runs (%s)", nf[k], res ? "" : e.message);
		if (!res)
			continue;
		json_t *j = json_loads(res, 0, NULL);
		double Ts = mus * pipe_w() * sin(a) * r * PIPE_L;
		char name[128];
		snprintf(name, sizeof name, "%s: static friction torque = mu_s w sin(a) r L", nf[k]);
		CHECK_REL(json_number_value(json_object_get(j, "static_friction_torque_n_m")), Ts, 1e-6, name);
		snprintf(name, sizeof name, "%s: breakover twist = T_s L / (2 GJ)", nf[k]);
		CHECK_REL(json_number_value(json_object_get(j, "twist_at_breakover_rad")), Ts * PIPE_L / (2 * GJ), 1e-6,
			  name);
		snprintf(name, sizeof name, "%s: rotating torque = mu_d w sin(a) r L", nf[k]);
		CHECK_REL(json_number_value(json_object_get(j, "rotating_friction_torque_n_m")), Ts * mud / mus, 1e-6,
			  name);
		json_decref(j);
		free(res);
		api_job_spec_free(&s);
	}
	/* vertical: no normal force, no friction torque at all */
	char b[4096];
	api_job_spec s;
	api_error e;
	snprintf(b, sizeof b,
		 "{\"kind\":\"torsional.stick_slip\"," MODEL_HEAD "},\"params\":{\"friction\":{\"static\":0.31,"
		 "\"dynamic\":0.217},\"top_drive\":{\"controller\":{\"type\":\"stiff\"},\"rpm\":\"80 rpm\"},"
		 "\"duration\":\"1 s\",\"tolerance\":0.02}}");
	char *res = run_body(b, &e, &s);
	json_t *j = res ? json_loads(res, 0, NULL) : NULL;
	CHECK(j && fabs(json_number_value(json_object_get(j, "static_friction_torque_n_m"))) < 1e-9 &&
		  strcmp(json_string_value(json_object_get(j, "regime")), "smooth") == 0,
	      "vertical, off bottom: no friction torque, smooth rotation (%s)", res ? "" : e.message);
	json_decref(j);
	free(res);
	if (res)
		api_job_spec_free(&s);
}

/* Friction off, stiff drive stepping to 30 rpm: the bit rings at the first torsional mode of
 * the string fixed at the top with the bit's inertia at the free end; modal.torsional of the
 * same model (its top.torsional "fixed", which the stick-slip kind ignores and lists) is the
 * reference. Frequency from the first and last upward crossings of the mean over ~40 periods;
 * tolerance 0.5 % (issue 17): the transport's travel-time tolerance is 1e-3. */
static void test_ring_frequency(void)
{
	char model[1024], b[4096];
	api_job_spec s;
	api_error e;
	snprintf(model, sizeof model,
		 "\"model\":{\"material\":{\"shear_modulus\":\"79.3 GPa\",\"density\":\"7850 kg/m3\"},"
		 "\"sections\":[{\"length\":\"1030 m\",\"outer_diameter\":\"5 in\",\"inner_diameter\":\"4.276 in\"},"
		 "{\"length\":\"180 m\",\"outer_diameter\":\"6.75 in\",\"inner_diameter\":\"2.8125 in\"}],"
		 "\"top\":{\"torsional\":\"fixed\"},\"bit\":{\"inertia\":\"35 kg*m2\"},"
		 "\"well\":{\"survey\":[{\"md\":0,\"inclination\":\"30 deg\"}]}}");
	snprintf(b, sizeof b, "{\"kind\":\"modal.torsional\",%s,\"params\":{\"modes\":2}}", model);
	char *mres = run_body(b, &e, &s);
	json_t *mj = mres ? json_loads(mres, 0, NULL) : NULL;
	double f1 = json_number_value(json_object_get(json_array_get(json_object_get(mj, "modes"), 0), "frequency_hz"));
	const json_t *ign = json_object_get(mj, "ignored");
	int listed = 0;
	for (size_t i = 0; i < json_array_size(ign); i++)
		listed |= strcmp(json_string_value(json_array_get(ign, i)), "model.well") == 0;
	CHECK(mj && f1 > 0 && listed, "modal.torsional of the model: f1 = %.6g Hz, model.well listed as ignored", f1);
	json_decref(mj);
	free(mres);
	if (mres)
		api_job_spec_free(&s);

	double T1 = 1 / f1;
	snprintf(b, sizeof b,
		 "{\"kind\":\"torsional.stick_slip\",%s,\"params\":{\"friction\":{\"static\":0,\"dynamic\":0},"
		 "\"top_drive\":{\"controller\":{\"type\":\"stiff\"},\"rpm\":\"30 rpm\"},\"duration\":%.6g,"
		 "\"output_interval\":%.6g,\"tolerance\":0.001}}",
		 model, 40.5 * T1, T1 / 400);
	char *res = run_body(b, &e, &s);
	json_t *j = res ? json_loads(res, 0, NULL) : NULL;
	CHECK(j != NULL, "friction off: the step response runs (%s)", j ? "" : e.message);
	if (!j)
		return;
	const json_t *t = json_object_get(j, "time_s"), *w = json_object_get(j, "bit_rpm");
	size_t n = json_array_size(t);
	double *tt = malloc(sizeof(double) * n), *yy = malloc(sizeof(double) * n);
	for (size_t i = 0; i < n; i++) { /* Hann window; the undamped ring's mean is the setpoint */
		tt[i] = json_number_value(json_array_get(t, i));
		yy[i] = (json_number_value(json_array_get(w, i)) - 30) * (0.5 - 0.5 * cos(2 * M_PI * (double)i / (double)(n - 1)));
	}
	/* the first mode's line: the peak of |DFT| near f1 on a grid of 0.04 % steps over +-20 %
	 * (its resolution well inside the 0.5 % asked); the window's leakage from mode 2 (at ~3 f1, some 80 bins away)
	 * moves the peak by far less than 0.1 % */
	double best = 0, fb = 0;
	for (int g = 0; g <= 1000; g++) {
		double f = f1 * (0.8 + 0.4 * g / 1000), re = 0, im = 0;
		for (size_t i = 0; i < n; i++) {
			re += yy[i] * cos(2 * M_PI * f * tt[i]);
			im += yy[i] * sin(2 * M_PI * f * tt[i]);
		}
		if (re * re + im * im > best) {
			best = re * re + im * im;
			fb = f;
		}
	}
	CHECK(fb > 0.8 * f1 && fb < 1.2 * f1, "the bit rings near f1 (peak at %.6g Hz)", fb);
	CHECK_REL(fb, f1, 5e-3, "ring frequency (DFT peak of the bit speed) = modal.torsional f1");
	free(tt);
	free(yy);
	const json_t *ign2 = json_object_get(j, "ignored");
	int top_listed = 0;
	for (size_t i = 0; i < json_array_size(ign2); i++)
		top_listed |= strcmp(json_string_value(json_array_get(ign2, i)), "model.top.torsional") == 0;
	CHECK(top_listed, "the stick-slip kind lists model.top.torsional as ignored (the top drive replaces it)");
	/* the CSV of the series */
	char *csv = NULL;
	int rc = api_result_csv("torsional.stick_slip", res, &csv, &e);
	CHECK(rc == 0 && strncmp(csv, "time_s,surface_rpm,bit_rpm,surface_torque_n_m,bit_torque_n_m\n", 61) == 0,
	      "the CSV has the five series");
	size_t lines = 0;
	for (const char *q = csv; q && *q; q++)
		lines += *q == '\n';
	CHECK(lines == n + 1, "the CSV has a row per sample (%zu rows, %zu samples)", lines - 1, n);
	free(csv);
	json_decref(j);
	free(res);
	api_job_spec_free(&s);
}

/* A Stribeck bit on a vertical string, a PI top drive: the time simulation agrees with the
 * stability analysis of the same request: at half the critical speed the oscillation grows
 * into stick-slip. */
static void stab_body(char *b, size_t n, double rpm)
{
	snprintf(b, n,
	    "{\"kind\":\"torsional.stick_slip\"," MODEL_HEAD ",\"bit\":{\"inertia\":\"40 kg*m2\"}},\"params\":{"
	    "\"friction\":{\"static\":0.3,\"dynamic\":0.2},\"top_drive\":{\"inertia\":\"2900 kg*m2\","
	    "\"controller\":{\"kp\":38000,\"ki\":100000},\"rpm\":\"%.6g rpm\"},\"bit\":{\"mode\":\"on_bottom\",\"law\":\"stribeck\",\"wob\":\"80 kN\","
	    "\"bit_radius\":\"4.25 in\",\"mu_static\":0.8,\"mu_dynamic\":0.5,\"decay_speed\":\"15 rpm\"},"
	    "\"duration\":\"60 s\",\"tolerance\":0.01}}",
		 rpm);
}

static void test_stability_agrees(void)
{
	char b[4096];
	api_job_spec s;
	api_error e;
	stab_body(b, sizeof b, 60.0);
	char *res = run_body(b, &e, &s);
	json_t *j = res ? json_loads(res, 0, NULL) : NULL;
	const json_t *stab = json_object_get(j, "stability");
	double crit = json_number_value(json_object_get(stab, "critical_rpm"));
	CHECK(j && crit > 0 && json_array_size(json_object_get(stab, "modes")) >= 1,
	      "on bottom with a Stribeck bit: stability with a critical speed (%.6g rpm) and modes (%s)", crit,
	      j ? "" : e.message);
	json_decref(j);
	free(res);
	if (res)
		api_job_spec_free(&s);
	if (!(crit > 0))
		return;
	static const struct {
		double factor;
		const char *regime;
	} cases[] = {{0.5, "stick_slip"}};
	/* Above the critical speed only small disturbances decay: the start from rest (the bit
	 * stuck, the string wound up to the bit's static torque) can land on the stick-slip limit
	 * cycle that coexists with stable rotation (a subcritical Hopf bifurcation of the Stribeck
	 * law, seen here up to 3 x the critical speed with this nearly reflecting drive), so the
	 * "decays above" half is the engine's small-perturbation test (tests/engine/test_stickslip.c). */
	for (int c = 0; c < (int)(sizeof cases / sizeof cases[0]); c++) {
		stab_body(b, sizeof b, cases[c].factor * crit);
		res = run_body(b, &e, &s);
		j = res ? json_loads(res, 0, NULL) : NULL;
		const char *reg = json_string_value(json_object_get(j, "regime"));
		CHECK(reg && strcmp(reg, cases[c].regime) == 0, "at %.1f x the critical speed the regime is %s (got %s)",
		      cases[c].factor, cases[c].regime, reg ? reg : e.message);
		json_decref(j);
		free(res);
		if (res)
			api_job_spec_free(&s);
	}
}

int main(void)
{
	test_refusals();
	test_canonical();
	test_statics();
	test_ring_frequency();
	test_stability_agrees();
	return check_done();
}
