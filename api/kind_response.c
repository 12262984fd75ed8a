/* api/kind_response.c: kinds response.frequency and response.time (thesis sec. 2.5.5-2.5.9,
 * 3.2.5, 3.3) on engine/response.h: the string's frequency response between two points and
 * its time response to an input history by FFT.
 *
 * Choices (binding for the canonical form):
 * - field: "axial" (default) or "torsional"; "lateral" is refused (422) until the lateral
 *   chain exposes an internal-force function to the response engine.
 * - Points: {"at": <length from the top> | "bit"}. "bit" is the bit node, below a sub placed
 *   at the bit; a length equal to the string's length is the node above such a sub.
 * - quantity: params.quantity, or output.quantity (both given: they must agree); canonical
 *   at params.quantity. "force" is the internal force at the output point: tension positive
 *   (axial), transmitted torque positive in the sense of rotation (torsional).
 * - Input forces and torques are external, positive downward / in the sense of rotation.
 * - Every value is SI in the canonical params; defaults are filled. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "kind_bar.h"
#include "params.h"
#include "units.h"

/* ---- response.frequency ---------------------------------------------------------------- */

/* A point on the string and a frequency grid, as kind_bar.c reads them. */
#define RSP_POINT_SCHEMA(extra)                                                                              \
	"{\"type\":\"object\",\"additionalProperties\":false,\"required\":[\"at\"],\"properties\":{"         \
	"\"at\":{\"type\":[\"number\",\"string\"],\"description\":\"length from the top, or "                \
	"\\\"bit\\\"\"}" extra "}}"
#define RSP_QUANTITY_SCHEMA                                                                                  \
	"{\"enum\":[\"displacement\",\"velocity\",\"acceleration\",\"force\"],\"default\":\"displacement\"," \
	"\"description\":\"at the output; force is the internal force (tension) or transmitted torque\"}"
#define RSP_GRID_SCHEMA                                                                                      \
	"{\"type\":\"object\",\"additionalProperties\":false,\"required\":[\"max\"],\"properties\":{"        \
	"\"min\":{\"type\":[\"number\",\"string\"],\"x-dimension\":\"frequency\",\"default\":0},"            \
	"\"max\":{\"type\":[\"number\",\"string\"],\"x-dimension\":\"frequency\"},"                          \
	"\"points\":{\"type\":\"integer\",\"minimum\":2,\"maximum\":20000,\"default\":500}}}"

const char api_response_frequency_schema[] =
    "{\"$schema\":\"https://json-schema.org/draft/2020-12/schema\",\"type\":\"object\","
    "\"additionalProperties\":false,\"required\":[\"input\",\"output\",\"frequency\"],\"properties\":{"
    "\"field\":{\"enum\":[\"axial\",\"torsional\"],\"default\":\"axial\"},"
    "\"input\":" RSP_POINT_SCHEMA(
	"") ","
	    "\"output\":" RSP_POINT_SCHEMA(
		",\"quantity\":" RSP_QUANTITY_SCHEMA) ","
						      "\"quantity\":" RSP_QUANTITY_SCHEMA ","
						      "\"frequency\":" RSP_GRID_SCHEMA "}}";

const char api_response_frequency_example[] =
    "{\"kind\":\"response.frequency\",\"model\":{"
    "\"material\":{\"youngs_modulus\":\"210 GPa\",\"density\":\"7800 kg/m3\"},"
    "\"sections\":[{\"name\":\"dp\",\"length\":\"400 m\",\"outer_diameter\":\"5 in\","
    "\"inner_diameter\":\"2.8 in\"},{\"name\":\"dc\",\"length\":\"120 m\",\"outer_diameter\":\"8 in\","
    "\"inner_diameter\":\"2.8 in\"}],"
    "\"top\":{\"axial\":{\"mass\":\"23765 kg\",\"stiffness\":\"1e7 N/m\",\"damping\":\"40000 N*s/m\"}},"
    "\"damping\":{\"model\":\"viscous\",\"coefficient\":\"100 N*s/m2\"}},"
    "\"params\":{\"field\":\"axial\",\"input\":{\"at\":\"bit\"},\"output\":{\"at\":\"bit\"},"
    "\"quantity\":\"displacement\",\"frequency\":{\"min\":\"0.1 Hz\",\"max\":\"30 Hz\",\"points\":600}}}";

static const char *const FREQ_KEYS[] = {"field", "input", "output", "quantity", "frequency", NULL};
static const char *const OUT_KEYS[] = {"at", "quantity", NULL};

int api_response_frequency_normalise(const api_kind *k, const api_model *model, const json_t *params,
				     json_t **canon, api_error *err)
{
	api_path p;
	eng_field f;
	double in_at, out_at, lo, hi;
	int n, q;
	*canon = NULL;
	api_path_init(&p, "params");
	double L = eng_model_length(&model->m);
	if (!params) {
		api_error_set(err, 422, "missing_field", "params",
			      "params is required (input, output, frequency)");
		return -1;
	}
	if (api_check_object(params, FREQ_KEYS, &p, err) != 0 ||
	    api_bar_get_field(params, &p, k->name, &f, err) != 0 ||
	    api_bar_get_point(params, "input", NULL, L, &p, &in_at, err) != 0 ||
	    api_bar_get_point(params, "output", OUT_KEYS, L, &p, &out_at, err) != 0 ||
	    api_bar_get_quantity(params, &p, &q, err) != 0 ||
	    api_bar_get_grid(params, "frequency", &p, &lo, &hi, &n, err) != 0)
		return -1;
	*canon = json_pack("{s:s,s:o,s:o,s:s,s:o}", "field", API_BAR_FIELDS[f == ENG_FIELD_AXIAL ? 0 : 1],
			   "input", api_bar_point_json(in_at), "output", api_bar_point_json(out_at),
			   "quantity", API_BAR_QUANTITIES[q], "frequency", api_bar_grid_json(lo, hi, n));
	if (!*canon) {
		api_bar_oom(err, k->name);
		return -1;
	}
	return 0;
}

/* Each point costs one condensation (or a banded solve for forces) over the chain's nodes:
 * ~2e-6 s per node and point measured on the build machine, with a factor 3 of margin. */
double api_response_frequency_cost(const api_kind *k, const api_model *model, const json_t *canon)
{
	double lo, hi;
	int n;
	(void)k;
	api_bar_grid_of(canon, "frequency", &lo, &hi, &n);
	return 1e-3 + 6e-6 * n * api_bar_model_nodes(model);
}

int api_response_frequency_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon,
			       json_t **result, api_error *err)
{
	const api_model *model = ctx->model;
	const eng_control *ctl = ctx->ctl;
	eng_field f = api_bar_canon_field(canon);
	eng_quantity q = api_bar_canon_quantity(canon);
	double lo, hi, in_at = api_bar_point_value(canon, "input"),
		       out_at = api_bar_point_value(canon, "output");
	int n, rc = -1, st;
	eng_chain *c = NULL;
	eng_rsp_point in, out;
	double *fr = NULL, *mag = NULL, *ph = NULL;
	eng_cplx *h = NULL;
	json_t *res = NULL;
	*result = NULL;
	api_bar_grid_of(canon, "frequency", &lo, &hi, &n);
	if ((st = api_bar_build(&model->m, f, in_at, out_at, &c, &in, &out))) {
		api_error_engine(err, st, k->name);
		goto out;
	}
	fr = malloc(sizeof(double) * (size_t)n);
	mag = malloc(sizeof(double) * (size_t)n);
	ph = malloc(sizeof(double) * (size_t)n);
	h = malloc(sizeof(eng_cplx) * (size_t)n);
	if (!fr || !mag || !ph || !h) {
		api_bar_oom(err, k->name);
		goto out;
	}
	for (int i = 0; i < n; i++)
		fr[i] = lo + (hi - lo) * i / (n - 1);
	eng_rsp_system s = eng_rsp_bar_system(c, &model->m, f);
	st = eng_rsp_frequency(&s, in, out, q, fr, n, ctl, h);
	if (st == ENG_ESING) {
		api_error_set(err, 422, "invalid_value", "params.frequency",
			      "%s: the string has a rigid-body motion (nothing holds it) or a pole at a grid "
			      "frequency; start the grid above 0 Hz or hold the string",
			      k->name);
		goto out;
	}
	if (st) {
		api_error_engine(err, st, k->name);
		goto out;
	}
	for (int i = 0; i < n; i++) {
		mag[i] = cabs(h[i]);
		ph[i] = carg(h[i]);
	}
	char unit[48];
	snprintf(unit, sizeof unit, "%s per %s", api_bar_unit_of(f, q), f == ENG_FIELD_AXIAL ? "N" : "N*m");
	res = json_pack("{s:s,s:s,s:O,s:O,s:o,s:o,s:o,s:{s:s,s:s,s:s}}", "field",
			API_BAR_FIELDS[f == ENG_FIELD_AXIAL ? 0 : 1], "quantity", API_BAR_QUANTITIES[q],
			"input", json_object_get(canon, "input"), "output", json_object_get(canon, "output"),
			"frequency_hz", api_json_doubles(fr, n, 1.0), "magnitude",
			api_json_doubles(mag, n, 1.0), "phase_rad", api_json_doubles(ph, n, 1.0), "units",
			"frequency_hz", "Hz", "magnitude", unit, "phase_rad",
			"rad, of the response relative to the force (e^{i w t})");
	if (!res) {
		api_bar_oom(err, k->name);
		goto out;
	}
	*result = res;
	rc = 0;
out:
	eng_chain_free(c);
	free(fr);
	free(mag);
	free(ph);
	free(h);
	return rc;
}

int api_response_frequency_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err)
{
	static const char *const cols[] = {"frequency_hz", "magnitude", "phase_rad"};
	return api_bar_arrays_csv(result, 3, cols, b, k->name, err);
}

/* ---- response.time --------------------------------------------------------------------- */

const char api_response_time_schema[] =
    "{\"$schema\":\"https://json-schema.org/draft/2020-12/schema\",\"type\":\"object\","
    "\"additionalProperties\":false,\"required\":[\"input\",\"output\",\"excitation\",\"duration\"],"
    "\"properties\":{"
    "\"field\":{\"enum\":[\"axial\",\"torsional\"],\"default\":\"axial\"},"
    "\"input\":" RSP_POINT_SCHEMA(
	"") ","
	    "\"output\":" RSP_POINT_SCHEMA(
		",\"quantity\":" RSP_QUANTITY_SCHEMA) ","
						      "\"quantity\":" RSP_QUANTITY_SCHEMA ","
						      "\"excitation\":{\"type\":\"object\","
						      "\"additionalProperties\":false,\"required\":[\"type\"]"
						      ","
						      "\"properties\":{\"type\":{\"enum\":[\"sine\","
						      "\"triangle\",\"pulse\",\"harmonics\",\"series\"]},"
						      "\"amplitude\":{\"type\":[\"number\",\"string\"]},"
						      "\"frequency\":{\"type\":[\"number\",\"string\"]},"
						      "\"phase\":{\"type\":[\"number\",\"string\"],"
						      "\"default\":0},\"start\":{\"type\":[\"number\","
						      "\"string\"],"
						      "\"default\":0},\"duration\":{\"type\":[\"number\","
						      "\"string\"]},\"rpm\":{\"type\":[\"number\",\"string\"],"
						      "\"x-dimension\":\"frequency\",\"x-unit\":\"rev/min\"},"
						      "\"harmonics\":{\"type\":\"array\",\"minItems\":1,"
						      "\"items\":{\"type\":\"object\","
						      "\"additionalProperties\":false,"
						      "\"required\":[\"order\",\"amplitude\"],\"properties\":"
						      "{\"order\":{\"type\":[\"number\",\"string\"]},"
						      "\"amplitude\":{\"type\":[\"number\",\"string\"]},"
						      "\"phase\":{\"type\":[\"number\",\"string\"],"
						      "\"default\":0}}}},"
						      "\"samples\":{\"type\":\"array\",\"minItems\":1,"
						      "\"items\":{\"type\":\"number\"}},"
						      "\"sample_dt\":{\"type\":[\"number\",\"string\"]}},"
						      "\"description\":\"type sine (amplitude, frequency, "
						      "phase), "
						      "triangle (amplitude, frequency), pulse (amplitude, "
						      "duration), harmonics (rpm: the rotation "
						      "speed, harmonics[]: order, amplitude, phase), series "
						      "(samples[] in N or N*m, sample_dt); all "
						      "take start, and sine/triangle/harmonics an optional "
						      "duration\"},"
						      "\"duration\":{\"type\":[\"number\",\"string\"],\"x-"
						      "dimension\":\"time\",\"description\":\"output window "
						      "from t = 0 (a time, at most 3600 s)\"},"
						      "\"dt\":{\"type\":[\"number\",\"string\"],\"x-"
						      "dimension\":\"time\",\"description\":\"output step; "
						      "default min(duration/1000, 1/(20 x the excitation's "
						      "bandwidth))\"},"
						      "\"tolerance\":{\"type\":\"number\",\"default\":0.001,"
						      "\"description\":\"relative RMS change allowed "
						      "when the FFT period is doubled and its step "
						      "halved\"}}}";

const char api_response_time_example[] =
    "{\"kind\":\"response.time\",\"model\":{"
    "\"material\":{\"youngs_modulus\":\"210 GPa\",\"density\":\"7800 kg/m3\"},"
    "\"sections\":[{\"name\":\"dp\",\"length\":\"400 m\",\"outer_diameter\":\"5 in\","
    "\"inner_diameter\":\"2.8 in\"},{\"name\":\"dc\",\"length\":\"120 m\",\"outer_diameter\":\"8 in\","
    "\"inner_diameter\":\"2.8 in\"}],"
    "\"top\":{\"axial\":{\"mass\":\"23765 kg\",\"stiffness\":\"1e7 N/m\",\"damping\":\"40000 N*s/m\"}},"
    "\"damping\":{\"model\":\"viscous\",\"coefficient\":\"100 N*s/m2\"}},"
    "\"params\":{\"input\":{\"at\":\"bit\"},\"output\":{\"at\":\"bit\"},\"quantity\":\"displacement\","
    "\"excitation\":{\"type\":\"harmonics\",\"rpm\":\"100 rpm\",\"harmonics\":[{\"order\":3,"
    "\"amplitude\":\"10 kN\"}]},\"duration\":\"10 s\"}}";

static const char *const TIME_KEYS[] = {"field",    "input", "output",	  "quantity", "excitation",
					"duration", "dt",    "tolerance", NULL};
static const char *const EXC_TYPES[] = {"sine", "triangle", "pulse", "harmonics", "series", NULL};

/* The harmonics of an excitation ({"rpm", "harmonics": [{"order", "amplitude", "phase"}]})
 * into e and the canonical c. 0, -1 with err, or -2 out of memory. */
static int exc_harmonics(const json_t *v, api_dim adim, api_path *p, eng_excitation *e, json_t *c,
			 api_error *err)
{
	static const char *const k_h[] = {"order", "amplitude", "phase", NULL};
	/* rpm as the lateral kinds read it: a bare number is rev/min, a string any frequency;
	 * the canonical form and the echo keep rev/min (the engine gets Hz) */
	double rpm = 0;
	if (api_get_quantity(v, "rpm", API_DIM_FREQUENCY, API_P_REQUIRED | API_P_LO_OPEN | API_P_RPM, 0,
			     RSP_MAX_FREQUENCY_HZ * 60.0, 0, p, &rpm, NULL, err) != 0)
		return -1;
	e->frequency = rpm / 60.0;
	const json_t *h = json_object_get(v, "harmonics");
	size_t o2 = api_path_key(p, "harmonics");
	if (!json_is_array(h) || json_array_size(h) < 1 || json_array_size(h) > ENG_RSP_MAX_HARMONICS) {
		api_error_set(err, 422, "invalid_value", p->s, "%s must be an array of 1 to %d harmonics",
			      p->s, ENG_RSP_MAX_HARMONICS);
		api_path_pop(p, o2);
		return -1;
	}
	json_t *ha = json_array();
	if (!ha || json_object_set_new(c, "harmonics", ha) != 0 ||
	    json_object_set_new(c, "rpm", json_real(rpm)) != 0) {
		api_path_pop(p, o2);
		return -2;
	}
	e->nharmonics = (int)json_array_size(h);
	for (int j = 0; j < e->nharmonics; j++) {
		const json_t *hj = json_array_get(h, (size_t)j);
		size_t o3 = api_path_index(p, (size_t)j);
		int bad =
		    api_check_object(hj, k_h, p, err) != 0 ||
		    api_get_quantity(hj, "order", API_DIM_NONE, API_P_REQUIRED | API_P_LO_OPEN, 0, 1000, 0, p,
				     &e->order[j], NULL, err) != 0 ||
		    api_get_quantity(hj, "amplitude", adim, API_P_REQUIRED, -API_MAX_MAGNITUDE,
				     API_MAX_MAGNITUDE, 0, p, &e->harmonic_amplitude[j], NULL, err) != 0 ||
		    api_get_quantity(hj, "phase", API_DIM_ANGLE, 0, -1e3, 1e3, 0, p, &e->harmonic_phase[j],
				     NULL, err) != 0;
		if (!bad && e->order[j] * e->frequency > RSP_MAX_FREQUENCY_HZ) {
			api_error_set(err, 422, "limit_exceeded", p->s,
				      "%s: order x rpm must be at most %g Hz", p->s, RSP_MAX_FREQUENCY_HZ);
			bad = 1;
		}
		api_path_pop(p, o3);
		if (bad) {
			api_path_pop(p, o2);
			return -1;
		}
		if (json_array_append_new(ha, json_pack("{s:f,s:f,s:f}", "order", e->order[j], "amplitude",
							e->harmonic_amplitude[j], "phase",
							e->harmonic_phase[j]))) {
			api_path_pop(p, o2);
			return -2;
		}
	}
	api_path_pop(p, o2);
	return 0;
}

/* A given series ({"samples": [SI numbers], "sample_dt"}) into e (e->nsamples) and c. 0, -1
 * with err, or -2 out of memory. */
static int exc_series(const json_t *v, api_path *p, eng_excitation *e, json_t *c, api_error *err)
{
	if (api_get_quantity(v, "sample_dt", API_DIM_TIME, API_P_REQUIRED | API_P_LO_OPEN, 0,
			     RSP_MAX_WINDOW_S, 0, p, &e->sample_dt, NULL, err) != 0)
		return -1;
	const json_t *sa = json_object_get(v, "samples");
	size_t o2 = api_path_key(p, "samples");
	if (!json_is_array(sa) || json_array_size(sa) < 1 || json_array_size(sa) > RSP_MAX_SERIES) {
		api_error_set(err, 422,
			      json_array_size(sa) > RSP_MAX_SERIES ? "limit_exceeded" : "invalid_value", p->s,
			      "%s must be an array of 1 to %d numbers (SI)", p->s, RSP_MAX_SERIES);
		api_path_pop(p, o2);
		return -1;
	}
	size_t ns = json_array_size(sa);
	double *xs = malloc(sizeof(double) * ns);
	json_t *ca = json_array();
	if (!xs || !ca || json_object_set_new(c, "samples", ca) != 0 ||
	    json_object_set_new(c, "sample_dt", json_real(e->sample_dt)) != 0) {
		free(xs);
		api_path_pop(p, o2);
		return -2;
	}
	for (size_t j = 0; j < ns; j++) {
		const json_t *x = json_array_get(sa, j);
		if (!json_is_number(x) || !isfinite(json_number_value(x)) ||
		    fabs(json_number_value(x)) > API_MAX_MAGNITUDE) {
			size_t o3 = api_path_index(p, j);
			api_error_set(err, 422, "invalid_value", p->s, "%s must be a finite number (SI)",
				      p->s);
			api_path_pop(p, o3);
			api_path_pop(p, o2);
			free(xs);
			return -1;
		}
		xs[j] = api_round_sig(json_number_value(x));
		if (json_array_append_new(ca, json_real(xs[j])) != 0) {
			free(xs);
			api_path_pop(p, o2);
			return -2;
		}
	}
	free(xs);
	e->nsamples = (int)ns;
	api_path_pop(p, o2);
	return 0;
}

/* Parses params.excitation into e (series samples borrowed from the JSON) and its canonical
 * JSON. dims: force or torque amplitudes. */
static int get_excitation(const json_t *params, api_dim adim, api_path *p, eng_excitation *e, json_t **cj,
			  api_error *err)
{
	static const char *const k_sine[] = {"type",  "amplitude", "frequency", "phase",
					     "start", "duration",  NULL};
	static const char *const k_tri[] = {"type", "amplitude", "frequency", "start", "duration", NULL};
	static const char *const k_pulse[] = {"type", "amplitude", "start", "duration", NULL};
	static const char *const k_harm[] = {"type", "rpm", "harmonics", "start", "duration", NULL};
	static const char *const k_series[] = {"type", "samples", "sample_dt", "start", NULL};
	static const char *const *const keys[] = {k_sine, k_tri, k_pulse, k_harm, k_series};
	const json_t *v = json_object_get(params, "excitation");
	size_t old = api_path_key(p, "excitation");
	int rc = -1, t;
	memset(e, 0, sizeof *e);
	*cj = NULL;
	if (!v) {
		api_error_set(err, 422, "missing_field", p->s, "%s is required", p->s);
		goto out;
	}
	if (!json_is_object(v)) {
		api_error_set(err, 422, "invalid_value", p->s, "%s must be an object", p->s);
		goto out;
	}
	if (api_bar_get_word(v, "type", EXC_TYPES, -1, p, &t, err) != 0 ||
	    api_check_object(v, keys[t], p, err) != 0)
		goto out;
	e->kind = (eng_exc_kind)t;
	if (api_get_quantity(v, "start", API_DIM_TIME, 0, 0, RSP_MAX_WINDOW_S, 0, p, &e->start, NULL, err) !=
	    0)
		goto out;
	if (t != ENG_EXC_SERIES && api_get_quantity(v, "duration", API_DIM_TIME,
						    (t == ENG_EXC_PULSE ? API_P_LO_OPEN : 0) |
							(t == ENG_EXC_PULSE ? API_P_REQUIRED : 0),
						    0, RSP_MAX_WINDOW_S, 0, p, &e->duration, NULL, err) != 0)
		goto out;
	if (t <= ENG_EXC_PULSE && api_get_quantity(v, "amplitude", adim, API_P_REQUIRED, -API_MAX_MAGNITUDE,
						   API_MAX_MAGNITUDE, 0, p, &e->amplitude, NULL, err) != 0)
		goto out;
	if ((t == ENG_EXC_SINE || t == ENG_EXC_TRIANGLE) &&
	    api_get_quantity(v, "frequency", API_DIM_FREQUENCY, API_P_REQUIRED | API_P_LO_OPEN, 0,
			     RSP_MAX_FREQUENCY_HZ, 0, p, &e->frequency, NULL, err) != 0)
		goto out;
	if (t == ENG_EXC_SINE &&
	    api_get_quantity(v, "phase", API_DIM_ANGLE, 0, -1e3, 1e3, 0, p, &e->phase, NULL, err) != 0)
		goto out;
	json_t *c = json_pack("{s:s,s:f}", "type", EXC_TYPES[t], "start", e->start);
	if (!c)
		goto oom;
	*cj = c;
	if (t != ENG_EXC_SERIES && json_object_set_new(c, "duration", json_real(e->duration)) != 0)
		goto oom;
	if (t <= ENG_EXC_PULSE && json_object_set_new(c, "amplitude", json_real(e->amplitude)) != 0)
		goto oom;
	if ((t == ENG_EXC_SINE || t == ENG_EXC_TRIANGLE) &&
	    json_object_set_new(c, "frequency", json_real(e->frequency)))
		goto oom;
	if (t == ENG_EXC_SINE && json_object_set_new(c, "phase", json_real(e->phase)) != 0)
		goto oom;
	int r = t == ENG_EXC_HARMONICS ? exc_harmonics(v, adim, p, e, c, err)
		: t == ENG_EXC_SERIES  ? exc_series(v, p, e, c, err)
				       : 0;
	if (r == -2)
		goto oom;
	if (r != 0)
		goto out;
	rc = 0;
	goto out;
oom:
	api_error_set(err, 500, "out_of_memory", "", "out of memory reading the excitation");
out:
	if (rc != 0) {
		json_decref(*cj);
		*cj = NULL;
	}
	api_path_pop(p, old);
	return rc;
}

/* The excitation from canonical JSON (series samples copied into *samples, caller frees). */
static int excitation_of(const json_t *c, eng_excitation *e, double **samples)
{
	memset(e, 0, sizeof *e);
	*samples = NULL;
	const char *t = json_string_value(json_object_get(c, "type"));
	for (int i = 0; t && EXC_TYPES[i]; i++)
		if (strcmp(t, EXC_TYPES[i]) == 0)
			e->kind = (eng_exc_kind)i;
	e->start = json_number_value(json_object_get(c, "start"));
	e->duration = json_number_value(json_object_get(c, "duration"));
	e->amplitude = json_number_value(json_object_get(c, "amplitude"));
	e->frequency = e->kind == ENG_EXC_HARMONICS ? json_number_value(json_object_get(c, "rpm")) / 60.0
						    : json_number_value(json_object_get(c, "frequency"));
	e->phase = json_number_value(json_object_get(c, "phase"));
	const json_t *h = json_object_get(c, "harmonics");
	e->nharmonics = (int)json_array_size(h);
	for (int j = 0; j < e->nharmonics && j < ENG_RSP_MAX_HARMONICS; j++) {
		const json_t *hj = json_array_get(h, (size_t)j);
		e->order[j] = json_number_value(json_object_get(hj, "order"));
		e->harmonic_amplitude[j] = json_number_value(json_object_get(hj, "amplitude"));
		e->harmonic_phase[j] = json_number_value(json_object_get(hj, "phase"));
	}
	const json_t *sa = json_object_get(c, "samples");
	if (json_is_array(sa)) {
		size_t n = json_array_size(sa);
		*samples = malloc(sizeof(double) * (n ? n : 1));
		if (!*samples)
			return -1;
		for (size_t j = 0; j < n; j++)
			(*samples)[j] = json_number_value(json_array_get(sa, j));
		e->samples = *samples;
		e->nsamples = (int)n;
		e->sample_dt = json_number_value(json_object_get(c, "sample_dt"));
	}
	return 0;
}

int api_response_time_normalise(const api_kind *k, const api_model *model, const json_t *params,
				json_t **canon, api_error *err)
{
	api_path p;
	eng_field f;
	double in_at, out_at, t_end, dt = 0, tol = 1e-3;
	int q;
	eng_excitation e;
	json_t *ej = NULL;
	*canon = NULL;
	api_path_init(&p, "params");
	double L = eng_model_length(&model->m);
	if (!params) {
		api_error_set(err, 422, "missing_field", "params",
			      "params is required (input, output, excitation, duration)");
		return -1;
	}
	if (api_check_object(params, TIME_KEYS, &p, err) != 0 ||
	    api_bar_get_field(params, &p, k->name, &f, err) != 0 ||
	    api_bar_get_point(params, "input", NULL, L, &p, &in_at, err) != 0 ||
	    api_bar_get_point(params, "output", OUT_KEYS, L, &p, &out_at, err) != 0 ||
	    api_bar_get_quantity(params, &p, &q, err) != 0 ||
	    api_get_quantity(params, "duration", API_DIM_TIME, API_P_REQUIRED | API_P_LO_OPEN, 0,
			     RSP_MAX_WINDOW_S, 0, &p, &t_end, NULL, err) != 0 ||
	    api_get_quantity(params, "dt", API_DIM_TIME, 0, 0, RSP_MAX_WINDOW_S, 0, &p, &dt, NULL, err) !=
		0 ||
	    api_get_quantity(params, "tolerance", API_DIM_NONE, 0, RSP_MIN_TOL, 0.1, 1e-3, &p, &tol, NULL,
			     err) != 0 ||
	    get_excitation(params, f == ENG_FIELD_AXIAL ? API_DIM_FORCE : API_DIM_TORQUE, &p, &e, &ej, err) !=
		0)
		return -1;
	double dto = dt > 0 ? dt : fmin(t_end / 1000, 1.0 / (20 * eng_exc_bandwidth(&e)));
	if (t_end / dto + 1 > RSP_MAX_OUTPUT_SAMPLES) {
		size_t old = api_path_key(&p, dt > 0 ? "dt" : "duration");
		api_error_set(
		    err, 422, "limit_exceeded", p.s,
		    "%s: duration / dt gives %.0f samples; at most %d are returned (a larger dt or a "
		    "shorter duration)",
		    p.s, t_end / dto + 1, RSP_MAX_OUTPUT_SAMPLES);
		api_path_pop(&p, old);
		json_decref(ej);
		return -1;
	}
	*canon = json_pack("{s:s,s:o,s:o,s:s,s:o,s:f,s:f,s:f}", "field",
			   API_BAR_FIELDS[f == ENG_FIELD_AXIAL ? 0 : 1], "input", api_bar_point_json(in_at),
			   "output", api_bar_point_json(out_at), "quantity", API_BAR_QUANTITIES[q],
			   "excitation", ej, "duration", t_end, "dt", dt, "tolerance", tol);
	if (!*canon) {
		api_bar_oom(err, k->name);
		return -1;
	}
	return 0;
}

/* The FFT length is ~1.25 (duration + decay) / dt_fft, evaluated ~5 times at ~1e-6 s per
 * frequency and node, plus the FFTs; the decay of a lightly damped string can reach minutes,
 * so the estimate assumes 60 s and the engine's own cap (ENG_RSP_MAX_FFT) bounds the rest. */
double api_response_time_cost(const api_kind *k, const api_model *model, const json_t *canon)
{
	eng_excitation e;
	double *smp = NULL;
	(void)k;
	excitation_of(json_object_get(canon, "excitation"), &e, &smp);
	double bw = eng_exc_bandwidth(&e);
	free(smp);
	double t_end = json_number_value(json_object_get(canon, "duration"));
	double dt = json_number_value(json_object_get(canon, "dt"));
	double dto = dt > 0 ? dt : fmin(t_end / 1000, 1.0 / (20 * bw));
	double dtf = dto;
	while (0.5 / dtf < 4 * bw)
		dtf *= 0.5;
	double n = 1.25 * (t_end + 60) / dtf;
	if (n > (double)ENG_RSP_MAX_FFT)
		n = (double)ENG_RSP_MAX_FFT;
	return 1e-2 + 5 * n * (1e-6 * api_bar_model_nodes(model) + 2e-7);
}

int api_response_time_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
			  api_error *err)
{
	const api_model *model = ctx->model;
	const eng_control *ctl = ctx->ctl;
	eng_field f = api_bar_canon_field(canon);
	eng_quantity q = api_bar_canon_quantity(canon);
	double in_at = api_bar_point_value(canon, "input"), out_at = api_bar_point_value(canon, "output");
	int rc = -1, st;
	eng_chain *c = NULL;
	eng_rsp_point in, out;
	eng_excitation e;
	double *smp = NULL;
	eng_time_result *r = NULL;
	json_t *res = NULL;
	*result = NULL;
	if (excitation_of(json_object_get(canon, "excitation"), &e, &smp) != 0) {
		api_bar_oom(err, k->name);
		goto out;
	}
	if ((st = api_bar_build(&model->m, f, in_at, out_at, &c, &in, &out))) {
		api_error_engine(err, st, k->name);
		goto out;
	}
	eng_rsp_system s = eng_rsp_bar_system(c, &model->m, f);
	eng_time_params tp = {json_number_value(json_object_get(canon, "duration")),
			      json_number_value(json_object_get(canon, "dt")),
			      json_number_value(json_object_get(canon, "tolerance")), 0};
	st = eng_rsp_time(&s, in, out, q, &e, &tp, ctl, &r);
	if (st == ENG_EMAXITER) {
		api_error_set(
		    err, 422, "invalid_value", "model.damping",
		    "%s: the impulse response does not decay within the FFT cap (%zu samples): the "
		    "string is too lightly damped for this window; add damping or shorten the duration",
		    k->name, ENG_RSP_MAX_FFT);
		goto out;
	}
	if (st == ENG_ESING) {
		api_error_set(err, 422, "invalid_value", "model.top",
			      "%s: the string has a rigid-body motion (nothing holds it), so its static "
			      "response is infinite; hold the top or the bit",
			      k->name);
		goto out;
	}
	if (st) {
		api_error_engine(err, st, k->name);
		goto out;
	}
	res = json_pack(
	    "{s:s,s:s,s:O,s:O,s:O,s:o,s:o,s:{s:f,s:f,s:f,s:f,s:I,s:f,s:f,s:f,s:f},s:{s:s,s:s}}", "field",
	    API_BAR_FIELDS[f == ENG_FIELD_AXIAL ? 0 : 1], "quantity", API_BAR_QUANTITIES[q], "input",
	    json_object_get(canon, "input"), "output", json_object_get(canon, "output"), "excitation",
	    json_object_get(canon, "excitation"), "time_s", api_json_doubles(r->time_s, r->n, 1.0), "value",
	    api_json_doubles(r->value, r->n, 1.0), "steps", "dt_s", r->dt, "dt_force_s", r->dt_force,
	    "dt_fft_s", r->dt_fft, "df_hz", r->df_hz, "nfft", (json_int_t)r->nfft, "period_s", r->period,
	    "decay_time_s", r->decay_time, "change_period_doubled", r->err_period, "change_step_halved",
	    r->err_step, "units", "time_s", "s", "value", api_bar_unit_of(f, q));
	if (!res) {
		api_bar_oom(err, k->name);
		goto out;
	}
	*result = res;
	rc = 0;
out:
	eng_time_result_free(r);
	eng_chain_free(c);
	free(smp);
	return rc;
}

int api_response_time_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err)
{
	static const char *const cols[] = {"time_s", "value"};
	return api_bar_arrays_csv(result, 2, cols, b, k->name, err);
}
