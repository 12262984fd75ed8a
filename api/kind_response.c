/* api/kind_response.c: kinds response.frequency, response.time and shock_absorber (thesis
 * sec. 2.5.5-2.5.9, 3.2.5-3.2.7, 3.3) on engine/response.h, and the request side of
 * identify.surface (sec. 3.2.6; its run needs the uploads directory, see the note there).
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
#include <strings.h>
#include <sys/stat.h>

#include "bar.h"
#include "kinds.h"
#include "logfile.h"
#include "response.h"
#include "params.h"
#include "units.h"

/* ---- Caps of these kinds (to be moved into api/limits.h by its owner) ------------------- */
#define RSP_MAX_POINTS	       20000 /* frequency points: 20000 x 3 numbers ~ 1 MB of JSON */
#define RSP_DEFAULT_POINTS     500
#define RSP_MAX_FREQUENCY_HZ   1000.0 /* as API_MAX_FREQUENCY_BAR_HZ: nothing above 1 kHz is measured */
#define RSP_MAX_OUTPUT_SAMPLES 200000 /* time samples returned: ~4 MB of JSON */
#define RSP_MAX_WINDOW_S       3600.0 /* one hour of simulated time */
#define RSP_MAX_SERIES	       200000 /* samples of a given time series (the body cap binds first) */
#define RSP_MIN_TOL	       1e-8   /* below this the doubling checks chase round-off */
#define SHOCK_MAX_SUBS	       ENG_RSP_MAX_CANDIDATES
#define SHOCK_MAX_BAND_POINTS  5000

/* ---- small readers ------------------------------------------------------------------- */

static void oom_error(api_error *err, const char *what)
{
	api_error_set(err, 500, "out_of_memory", "", "%s: out of memory", what);
}


/* obj[key] as one of words (NULL-terminated); def when absent (def < 0: required). */
static int get_word(const json_t *obj, const char *key, const char *const *words, int def, api_path *p,
		    int *out, api_error *err)
{
	const json_t *v = json_object_get(obj, key);
	size_t old = api_path_key(p, key);
	char list[256] = "";
	int rc = -1;
	if (!v && def >= 0) {
		*out = def;
		rc = 0;
		goto out;
	}
	if (json_is_string(v))
		for (int i = 0; words[i]; i++)
			if (strcmp(json_string_value(v), words[i]) == 0) {
				*out = i;
				rc = 0;
				goto out;
			}
	for (int i = 0; words[i]; i++) {
		size_t n = strlen(list);
		snprintf(list + n, sizeof list - n, "%s\"%s\"", i ? ", " : "", words[i]);
	}
	api_error_set(err, v ? 422 : 422, v ? "invalid_value" : "missing_field", p->s, "%s must be one of %s",
		      p->s, list);
out:
	api_path_pop(p, old);
	return rc;
}

static const char *const FIELDS[] = {"axial", "torsional", "lateral", NULL};
static const char *const QUANTITIES[] = {"displacement", "velocity", "acceleration", "force", NULL};

static int get_field(const json_t *params, api_path *p, const char *kind, eng_field *f, api_error *err)
{
	int i;
	if (get_word(params, "field", FIELDS, 0, p, &i, err) != 0)
		return -1;
	if (i == 2) {
		size_t old = api_path_key(p, "field");
		api_error_set(err, 422, "invalid_value", p->s,
			      "%s: the lateral field is not available for %s yet (use axial or torsional)",
			      p->s, kind);
		api_path_pop(p, old);
		return -1;
	}
	*f = i == 0 ? ENG_FIELD_AXIAL : ENG_FIELD_TORSIONAL;
	return 0;
}

/* A point {"at": length | "bit"}; *at = -1 for the bit. */
static int get_point(const json_t *params, const char *key, const char *const *extra, double L, api_path *p,
		     double *at, api_error *err)
{
	static const char *const base_keys[] = {"at", NULL};
	const json_t *v = json_object_get(params, key);
	size_t old = api_path_key(p, key);
	int rc = -1;
	if (!v) {
		api_error_set(err, 422, "missing_field", p->s,
			      "%s is required ({\"at\": <length> or \"bit\"})", p->s);
		goto out;
	}
	if (api_check_object(v, extra ? extra : base_keys, p, err) != 0)
		goto out;
	const json_t *a = json_object_get(v, "at");
	if (json_is_string(a) && strcmp(json_string_value(a), "bit") == 0) {
		*at = -1;
		rc = 0;
		goto out;
	}
	if (api_get_quantity(v, "at", API_DIM_LENGTH, API_P_REQUIRED, 0, L, 0, p, at, NULL, err) != 0)
		goto out;
	rc = 0;
out:
	api_path_pop(p, old);
	return rc;
}

static json_t *point_json(double at)
{
	return at < 0 ? json_pack("{s:s}", "at", "bit") : json_pack("{s:f}", "at", at);
}

static double point_value(const json_t *canon, const char *key)
{
	const json_t *a = json_object_get(json_object_get(canon, key), "at");
	return json_is_string(a) ? -1 : json_number_value(a);
}

/* A frequency grid {"min", "max", "points"}. */
static int get_grid(const json_t *params, const char *key, api_path *p, double *lo, double *hi, int *n,
		    api_error *err)
{
	static const char *const keys[] = {"min", "max", "points", NULL};
	const json_t *v = json_object_get(params, key);
	size_t old = api_path_key(p, key);
	int rc = -1;
	if (!v) {
		api_error_set(err, 422, "missing_field", p->s,
			      "%s is required ({\"min\", \"max\", \"points\"})", p->s);
		goto out;
	}
	if (api_check_object(v, keys, p, err) != 0 ||
	    api_get_quantity(v, "min", API_DIM_FREQUENCY, 0, 0, RSP_MAX_FREQUENCY_HZ, 0, p, lo, NULL, err) != 0 ||
	    api_get_quantity(v, "max", API_DIM_FREQUENCY, API_P_REQUIRED | API_P_LO_OPEN, 0, RSP_MAX_FREQUENCY_HZ, 0, p, hi, NULL, err) != 0 ||
	    api_get_int(v, "points", RSP_DEFAULT_POINTS, 2, RSP_MAX_POINTS, p, n, err) != 0)
		goto out;
	if (!(*hi > *lo)) {
		size_t o2 = api_path_key(p, "max");
		api_error_set(err, 422, "invalid_value", p->s, "%s must be greater than %s.min", p->s, key);
		api_path_pop(p, o2);
		goto out;
	}
	rc = 0;
out:
	api_path_pop(p, old);
	return rc;
}

static json_t *grid_json(double lo, double hi, int n)
{
	return json_pack("{s:f,s:f,s:i}", "min", lo, "max", hi, "points", n);
}

static void grid_of(const json_t *canon, const char *key, double *lo, double *hi, int *n)
{
	const json_t *g = json_object_get(canon, key);
	*lo = json_number_value(json_object_get(g, "min"));
	*hi = json_number_value(json_object_get(g, "max"));
	*n = (int)json_integer_value(json_object_get(g, "points"));
}

static eng_field canon_field(const json_t *canon)
{
	const char *f = json_string_value(json_object_get(canon, "field"));
	return f && strcmp(f, "torsional") == 0 ? ENG_FIELD_TORSIONAL : ENG_FIELD_AXIAL;
}

static eng_quantity canon_quantity(const json_t *canon)
{
	const char *q = json_string_value(json_object_get(canon, "quantity"));
	for (int i = 0; q && QUANTITIES[i]; i++)
		if (strcmp(q, QUANTITIES[i]) == 0)
			return (eng_quantity)i;
	return ENG_QTY_DISPLACEMENT;
}

/* quantity at params.quantity or params.output.quantity */
static int get_quantity(const json_t *params, api_path *p, int *q, api_error *err)
{
	int a = -1, b = -1;
	if (json_object_get(params, "quantity") &&
	    get_word(params, "quantity", QUANTITIES, -1, p, &a, err) != 0)
		return -1;
	const json_t *o = json_object_get(params, "output");
	if (json_object_get(o, "quantity")) {
		size_t old = api_path_key(p, "output");
		int rc = get_word(o, "quantity", QUANTITIES, -1, p, &b, err);
		if (rc == 0 && a >= 0 && a != b) {
			size_t o2 = api_path_key(p, "quantity");
			api_error_set(err, 422, "invalid_value", p->s, "%s disagrees with params.quantity",
				      p->s);
			api_path_pop(p, o2);
			rc = -1;
		}
		api_path_pop(p, old);
		if (rc != 0)
			return -1;
	}
	*q = a >= 0 ? a : b >= 0 ? b : 0;
	return 0;
}

static const char *unit_of(eng_field f, eng_quantity q)
{
	int ax = f == ENG_FIELD_AXIAL;
	switch (q) {
	case ENG_QTY_VELOCITY:
		return ax ? "m/s" : "rad/s";
	case ENG_QTY_ACCELERATION:
		return ax ? "m/s2" : "rad/s2";
	case ENG_QTY_FORCE:
		return ax ? "N" : "N*m";
	default:
		return ax ? "m" : "rad";
	}
}

/* The chain with the input and output points as masters. */
static int build(const eng_model *m, eng_field f, double in_at, double out_at, eng_chain **c,
		 eng_rsp_point *in, eng_rsp_point *out)
{
	double at[2];
	int node[2] = {-1, -1}, n = 0;
	if (in_at >= 0)
		at[n++] = in_at;
	if (out_at >= 0)
		at[n++] = out_at;
	int st = eng_bar_chain_alloc(m, f, at, n, NULL, 0, c, node);
	if (st)
		return st;
	int bit = eng_chain_nnodes(*c) - 1, k = 0;
	in->node = in_at >= 0 ? node[k++] : bit;
	out->node = out_at >= 0 ? node[k] : bit;
	in->dof = out->dof = 0;
	return eng_rsp_master_index(*c, *in) < 0 ? ENG_EINVAL : ENG_OK; /* a fixed input point */
}

static double model_nodes(const api_model *model)
{
	return model->m.nsections + model->m.ncomponents + 4.0;
}

/* ---- response.frequency ---------------------------------------------------------------- */

const char api_response_frequency_schema[] =
    "{\"$schema\":\"https://json-schema.org/draft/2020-12/schema\",\"type\":\"object\","
    "\"additionalProperties\":false,\"required\":[\"input\",\"output\",\"frequency\"],\"properties\":{"
    "\"field\":{\"enum\":[\"axial\",\"torsional\"],\"default\":\"axial\"},"
    "\"input\":{\"type\":\"object\",\"properties\":{\"at\":{\"description\":\"length from the top, or "
    "\\\"bit\\\"\"}},\"description\":\"where the unit harmonic force (torque) acts\"},"
    "\"output\":{\"type\":\"object\",\"properties\":{\"at\":{},\"quantity\":{}}},"
    "\"quantity\":{\"enum\":[\"displacement\",\"velocity\",\"acceleration\",\"force\"],"
    "\"default\":\"displacement\",\"description\":\"at the output; force is the internal force "
    "(tension) or transmitted torque\"},"
    "\"frequency\":{\"type\":\"object\",\"properties\":{\"min\":{\"default\":0},\"max\":{},"
    "\"points\":{\"type\":\"integer\",\"minimum\":2,\"maximum\":20000,\"default\":500}}}}}";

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
	    get_field(params, &p, k->name, &f, err) != 0 ||
	    get_point(params, "input", NULL, L, &p, &in_at, err) != 0 ||
	    get_point(params, "output", OUT_KEYS, L, &p, &out_at, err) != 0 ||
	    get_quantity(params, &p, &q, err) != 0 ||
	    get_grid(params, "frequency", &p, &lo, &hi, &n, err) != 0)
		return -1;
	*canon = json_pack("{s:s,s:o,s:o,s:s,s:o}", "field", FIELDS[f == ENG_FIELD_AXIAL ? 0 : 1], "input",
			   point_json(in_at), "output", point_json(out_at), "quantity", QUANTITIES[q],
			   "frequency", grid_json(lo, hi, n));
	if (!*canon) {
		oom_error(err, k->name);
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
	grid_of(canon, "frequency", &lo, &hi, &n);
	return 1e-3 + 6e-6 * n * model_nodes(model);
}

int api_response_frequency_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
		api_error *err)
{
	const api_model *model = ctx->model;
	const eng_control *ctl = ctx->ctl;
	eng_field f = canon_field(canon);
	eng_quantity q = canon_quantity(canon);
	double lo, hi, in_at = point_value(canon, "input"), out_at = point_value(canon, "output");
	int n, rc = -1, st;
	eng_chain *c = NULL;
	eng_rsp_point in, out;
	double *fr = NULL, *mag = NULL, *ph = NULL;
	eng_cplx *h = NULL;
	json_t *res = NULL;
	*result = NULL;
	grid_of(canon, "frequency", &lo, &hi, &n);
	if ((st = build(&model->m, f, in_at, out_at, &c, &in, &out))) {
		api_error_engine(err, st, k->name);
		goto out;
	}
	fr = malloc(sizeof(double) * (size_t)n);
	mag = malloc(sizeof(double) * (size_t)n);
	ph = malloc(sizeof(double) * (size_t)n);
	h = malloc(sizeof(eng_cplx) * (size_t)n);
	if (!fr || !mag || !ph || !h) {
		oom_error(err, k->name);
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
	snprintf(unit, sizeof unit, "%s per %s", unit_of(f, q), f == ENG_FIELD_AXIAL ? "N" : "N*m");
	res = json_pack("{s:s,s:s,s:O,s:O,s:o,s:o,s:o,s:{s:s,s:s,s:s}}", "field",
			FIELDS[f == ENG_FIELD_AXIAL ? 0 : 1], "quantity", QUANTITIES[q], "input",
			json_object_get(canon, "input"), "output", json_object_get(canon, "output"),
			"frequency_hz", api_json_doubles(fr, n, 1.0), "magnitude", api_json_doubles(mag, n, 1.0), "phase_rad",
			api_json_doubles(ph, n, 1.0), "units", "frequency_hz", "Hz", "magnitude", unit, "phase_rad",
			"rad, of the response relative to the force (e^{i w t})");
	if (!res) {
		oom_error(err, k->name);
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

/* Rows of the parallel arrays names[0..ncol-1] of result. */
static int arrays_csv(const json_t *result, int ncol, const char *const *names, api_buf *b, const char *kind,
		      api_error *err)
{
	const json_t *a[8];
	size_t n = 0;
	for (int j = 0; j < ncol; j++) {
		a[j] = json_object_get(result, names[j]);
		if (!json_is_array(a[j])) {
			api_error_set(err, 422, "invalid_value", names[j], "the result has no %s array",
				      names[j]);
			return -1;
		}
		n = j == 0 ? json_array_size(a[j]) : (json_array_size(a[j]) < n ? json_array_size(a[j]) : n);
	}
	for (int j = 0; j < ncol; j++)
		api_buf_printf(b, "%s%s", j ? "," : "", names[j]);
	api_buf_printf(b, "\n");
	for (size_t i = 0; i < n && !b->failed; i++)
		for (int j = 0; j < ncol; j++)
			api_buf_printf(b, "%.12g%s", json_number_value(json_array_get(a[j], i)),
				       j + 1 < ncol ? "," : "\n");
	if (b->failed) {
		api_error_set(err, 500, "engine_error", "", "%s: the table is too large", kind);
		return -1;
	}
	return 0;
}

int api_response_frequency_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err)
{
	static const char *const cols[] = {"frequency_hz", "magnitude", "phase_rad"};
	return arrays_csv(result, 3, cols, b, k->name, err);
}

/* ---- response.time --------------------------------------------------------------------- */

const char api_response_time_schema[] =
    "{\"$schema\":\"https://json-schema.org/draft/2020-12/schema\",\"type\":\"object\","
    "\"additionalProperties\":false,\"required\":[\"input\",\"output\",\"excitation\",\"duration\"],"
    "\"properties\":{"
    "\"field\":{\"enum\":[\"axial\",\"torsional\"],\"default\":\"axial\"},"
    "\"input\":{\"type\":\"object\"},\"output\":{\"type\":\"object\"},"
    "\"quantity\":{\"enum\":[\"displacement\",\"velocity\",\"acceleration\",\"force\"],\"default\":"
    "\"displacement\"},"
    "\"excitation\":{\"type\":\"object\",\"description\":\"type sine (amplitude, frequency, phase), "
    "triangle (amplitude, frequency), pulse (amplitude, duration), harmonics (rpm: the rotation "
    "speed, harmonics[]: order, amplitude, phase), series (samples[] in N or N*m, sample_dt); all "
    "take start, and sine/triangle/harmonics an optional duration\"},"
    "\"duration\":{\"description\":\"output window from t = 0 (a time, at most 3600 s)\"},"
    "\"dt\":{\"description\":\"output step; default min(duration/1000, 1/(20 x the excitation's "
    "bandwidth))\"},"
    "\"tolerance\":{\"type\":\"number\",\"default\":0.001,\"description\":\"relative RMS change allowed "
    "when the FFT period is doubled and its step halved\"}}}";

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
	static const char *const k_h[] = {"order", "amplitude", "phase", NULL};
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
	if (get_word(v, "type", EXC_TYPES, -1, p, &t, err) != 0 || api_check_object(v, keys[t], p, err) != 0)
		goto out;
	e->kind = (eng_exc_kind)t;
	if (api_get_quantity(v, "start", API_DIM_TIME, 0, 0, RSP_MAX_WINDOW_S, 0, p, &e->start, NULL, err) != 0)
		goto out;
	if (t != ENG_EXC_SERIES && api_get_quantity(v, "duration", API_DIM_TIME, (t == ENG_EXC_PULSE ? API_P_LO_OPEN : 0) | (t == ENG_EXC_PULSE ? API_P_REQUIRED : 0), 0, RSP_MAX_WINDOW_S, 0, p, &e->duration, NULL, err) != 0)
		goto out;
	if (t <= ENG_EXC_PULSE && api_get_quantity(v, "amplitude", adim, API_P_REQUIRED, -API_MAX_MAGNITUDE, API_MAX_MAGNITUDE, 0, p, &e->amplitude, NULL, err) != 0)
		goto out;
	if ((t == ENG_EXC_SINE || t == ENG_EXC_TRIANGLE) &&
	    api_get_quantity(v, "frequency", API_DIM_FREQUENCY, API_P_REQUIRED | API_P_LO_OPEN, 0, RSP_MAX_FREQUENCY_HZ, 0, p, &e->frequency, NULL, err) != 0)
		goto out;
	if (t == ENG_EXC_SINE && api_get_quantity(v, "phase", API_DIM_ANGLE, 0, -1e3, 1e3, 0, p, &e->phase, NULL, err) != 0)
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
	if (t == ENG_EXC_HARMONICS) {
		if (api_get_quantity(v, "rpm", API_DIM_FREQUENCY, API_P_REQUIRED | API_P_LO_OPEN, 0, RSP_MAX_FREQUENCY_HZ, 0, p, &e->frequency, NULL, err) != 0)
			goto out;
		const json_t *h = json_object_get(v, "harmonics");
		size_t o2 = api_path_key(p, "harmonics");
		if (!json_is_array(h) || json_array_size(h) < 1 ||
		    json_array_size(h) > ENG_RSP_MAX_HARMONICS) {
			api_error_set(err, 422, "invalid_value", p->s,
				      "%s must be an array of 1 to %d harmonics", p->s,
				      ENG_RSP_MAX_HARMONICS);
			api_path_pop(p, o2);
			goto out;
		}
		json_t *ha = json_array();
		if (!ha || json_object_set_new(c, "harmonics", ha) != 0 ||
		    json_object_set_new(c, "rpm", json_real(e->frequency)) != 0) {
			api_path_pop(p, o2);
			goto oom;
		}
		e->nharmonics = (int)json_array_size(h);
		for (int j = 0; j < e->nharmonics; j++) {
			const json_t *hj = json_array_get(h, (size_t)j);
			size_t o3 = api_path_index(p, (size_t)j);
			int bad =
			    api_check_object(hj, k_h, p, err) != 0 ||
			    api_get_quantity(hj, "order", API_DIM_NONE, API_P_REQUIRED | API_P_LO_OPEN, 0, 1000, 0, p, &e->order[j], NULL, err) != 0 ||
			    api_get_quantity(hj, "amplitude", adim, API_P_REQUIRED, -API_MAX_MAGNITUDE, API_MAX_MAGNITUDE, 0, p, &e->harmonic_amplitude[j], NULL, err) != 0 ||
			    api_get_quantity(hj, "phase", API_DIM_ANGLE, 0, -1e3, 1e3, 0, p, &e->harmonic_phase[j], NULL, err) != 0;
			if (!bad && e->order[j] * e->frequency > RSP_MAX_FREQUENCY_HZ) {
				api_error_set(err, 422, "limit_exceeded", p->s,
					      "%s: order x rpm must be at most %g Hz", p->s,
					      RSP_MAX_FREQUENCY_HZ);
				bad = 1;
			}
			api_path_pop(p, o3);
			if (bad) {
				api_path_pop(p, o2);
				goto out;
			}
			if (json_array_append_new(ha, json_pack("{s:f,s:f,s:f}", "order", e->order[j],
								"amplitude", e->harmonic_amplitude[j],
								"phase", e->harmonic_phase[j]))) {
				api_path_pop(p, o2);
				goto oom;
			}
		}
		api_path_pop(p, o2);
	}
	if (t == ENG_EXC_SERIES) {
		if (api_get_quantity(v, "sample_dt", API_DIM_TIME, API_P_REQUIRED | API_P_LO_OPEN, 0, RSP_MAX_WINDOW_S, 0, p, &e->sample_dt, NULL, err) !=
		    0)
			goto out;
		const json_t *sa = json_object_get(v, "samples");
		size_t o2 = api_path_key(p, "samples");
		if (!json_is_array(sa) || json_array_size(sa) < 1 || json_array_size(sa) > RSP_MAX_SERIES) {
			api_error_set(
			    err, 422,
			    json_array_size(sa) > RSP_MAX_SERIES ? "limit_exceeded" : "invalid_value", p->s,
			    "%s must be an array of 1 to %d numbers (SI)", p->s, RSP_MAX_SERIES);
			api_path_pop(p, o2);
			goto out;
		}
		size_t ns = json_array_size(sa);
		double *xs = malloc(sizeof(double) * ns);
		json_t *ca = json_array();
		if (!xs || !ca || json_object_set_new(c, "samples", ca) != 0 ||
		    json_object_set_new(c, "sample_dt", json_real(e->sample_dt)) != 0) {
			free(xs);
			api_path_pop(p, o2);
			goto oom;
		}
		for (size_t j = 0; j < ns; j++) {
			const json_t *x = json_array_get(sa, j);
			if (!json_is_number(x) || !isfinite(json_number_value(x)) ||
			    fabs(json_number_value(x)) > API_MAX_MAGNITUDE) {
				size_t o3 = api_path_index(p, j);
				api_error_set(err, 422, "invalid_value", p->s,
					      "%s must be a finite number (SI)", p->s);
				api_path_pop(p, o3);
				api_path_pop(p, o2);
				free(xs);
				goto out;
			}
			xs[j] = api_round_sig(json_number_value(x));
			if (json_array_append_new(ca, json_real(xs[j])) != 0) {
				free(xs);
				api_path_pop(p, o2);
				goto oom;
			}
		}
		free(xs);
		e->nsamples = (int)ns;
		api_path_pop(p, o2);
	}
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
	e->frequency =
	    json_number_value(json_object_get(c, e->kind == ENG_EXC_HARMONICS ? "rpm" : "frequency"));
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
	    get_field(params, &p, k->name, &f, err) != 0 ||
	    get_point(params, "input", NULL, L, &p, &in_at, err) != 0 ||
	    get_point(params, "output", OUT_KEYS, L, &p, &out_at, err) != 0 ||
	    get_quantity(params, &p, &q, err) != 0 ||
	    api_get_quantity(params, "duration", API_DIM_TIME, API_P_REQUIRED | API_P_LO_OPEN, 0, RSP_MAX_WINDOW_S, 0, &p, &t_end, NULL, err) != 0 ||
	    api_get_quantity(params, "dt", API_DIM_TIME, 0, 0, RSP_MAX_WINDOW_S, 0, &p, &dt, NULL, err) != 0 ||
	    api_get_quantity(params, "tolerance", API_DIM_NONE, 0, RSP_MIN_TOL, 0.1, 1e-3, &p, &tol, NULL, err) != 0 ||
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
	*canon = json_pack("{s:s,s:o,s:o,s:s,s:o,s:f,s:f,s:f}", "field", FIELDS[f == ENG_FIELD_AXIAL ? 0 : 1],
			   "input", point_json(in_at), "output", point_json(out_at), "quantity",
			   QUANTITIES[q], "excitation", ej, "duration", t_end, "dt", dt, "tolerance", tol);
	if (!*canon) {
		oom_error(err, k->name);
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
	return 1e-2 + 5 * n * (1e-6 * model_nodes(model) + 2e-7);
}

int api_response_time_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
		api_error *err)
{
	const api_model *model = ctx->model;
	const eng_control *ctl = ctx->ctl;
	eng_field f = canon_field(canon);
	eng_quantity q = canon_quantity(canon);
	double in_at = point_value(canon, "input"), out_at = point_value(canon, "output");
	int rc = -1, st;
	eng_chain *c = NULL;
	eng_rsp_point in, out;
	eng_excitation e;
	double *smp = NULL;
	eng_time_result *r = NULL;
	json_t *res = NULL;
	*result = NULL;
	if (excitation_of(json_object_get(canon, "excitation"), &e, &smp) != 0) {
		oom_error(err, k->name);
		goto out;
	}
	if ((st = build(&model->m, f, in_at, out_at, &c, &in, &out))) {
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
	res = json_pack("{s:s,s:s,s:O,s:O,s:O,s:o,s:o,s:{s:f,s:f,s:f,s:f,s:I,s:f,s:f,s:f,s:f},s:{s:s,s:s}}",
			"field", FIELDS[f == ENG_FIELD_AXIAL ? 0 : 1], "quantity", QUANTITIES[q], "input",
			json_object_get(canon, "input"), "output", json_object_get(canon, "output"),
			"excitation", json_object_get(canon, "excitation"), "time_s",
			api_json_doubles(r->time_s, r->n, 1.0), "value", api_json_doubles(r->value, r->n, 1.0), "steps", "dt_s", r->dt,
			"dt_force_s", r->dt_force, "dt_fft_s", r->dt_fft, "df_hz", r->df_hz, "nfft", (json_int_t)r->nfft, "period_s",
			r->period, "decay_time_s", r->decay_time, "change_period_doubled", r->err_period,
			"change_step_halved", r->err_step, "units", "time_s", "s", "value", unit_of(f, q));
	if (!res) {
		oom_error(err, k->name);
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
	return arrays_csv(result, 2, cols, b, k->name, err);
}

/* ---- shock_absorber -------------------------------------------------------------------- */

const char api_shock_schema[] =
    "{\"$schema\":\"https://json-schema.org/draft/2020-12/schema\",\"type\":\"object\","
    "\"additionalProperties\":false,\"required\":[\"frequency\"],\"properties\":{"
    "\"field\":{\"enum\":[\"axial\",\"torsional\"],\"default\":\"axial\"},"
    "\"subs\":{\"type\":\"array\",\"maxItems\":64,\"items\":{\"type\":\"object\",\"properties\":{"
    "\"name\":{\"type\":\"string\"},\"stiffness\":{},\"damping\":{\"default\":0},"
    "\"at\":{\"default\":\"bit\",\"description\":\"a length from the top, or \\\"bit\\\": directly "
    "above the bit\"}}}},"
    "\"frequency\":{\"type\":\"object\",\"properties\":{\"min\":{},\"max\":{},\"points\":{}}},"
    "\"operating\":{\"type\":\"object\",\"description\":\"the band order x rpm for the summaries\","
    "\"properties\":{\"rpm_min\":{},\"rpm_max\":{},\"order\":{\"default\":1},"
    "\"band_points\":{\"type\":\"integer\",\"default\":200}}},"
    "\"design\":{\"type\":\"object\",\"description\":\"search the stiffness (and damping) minimising the "
    "band-averaged bit force with the peak bit displacement amplification under a limit; needs "
    "operating\",\"properties\":{\"stiffness_min\":{},\"stiffness_max\":{},\"damping_min\":{\"default\":0},"
    "\"damping_max\":{\"description\":\"default damping_min: damping fixed\"},"
    "\"max_displacement_amplification\":{\"type\":\"number\"},\"at\":{\"default\":\"bit\"}}}}}";

const char api_shock_example[] =
    "{\"kind\":\"shock_absorber\",\"model\":{"
    "\"material\":{\"youngs_modulus\":\"210 GPa\",\"density\":\"7800 kg/m3\"},"
    "\"sections\":[{\"name\":\"dp\",\"length\":\"400 m\",\"outer_diameter\":\"5 in\","
    "\"inner_diameter\":\"2.8 in\"},{\"name\":\"dc\",\"length\":\"120 m\",\"outer_diameter\":\"8 in\","
    "\"inner_diameter\":\"2.8 in\"}],"
    "\"top\":{\"axial\":{\"mass\":\"23765 kg\",\"stiffness\":\"1e7 N/m\",\"damping\":\"40000 N*s/m\"}},"
    "\"damping\":{\"model\":\"viscous\",\"coefficient\":\"100 N*s/m2\"}},"
    "\"params\":{\"subs\":[{\"name\":\"sub1\",\"stiffness\":\"80000 lbf/in\",\"damping\":\"800 N*s/m\"},"
    "{\"name\":\"sub3\",\"stiffness\":\"30000 lbf/in\",\"damping\":\"300 N*s/m\"}],"
    "\"frequency\":{\"min\":\"0.1 Hz\",\"max\":\"30 Hz\",\"points\":300},"
    "\"operating\":{\"rpm_min\":\"60 rpm\",\"rpm_max\":\"200 rpm\",\"order\":3},"
    "\"design\":{\"stiffness_min\":\"30000 lbf/in\",\"stiffness_max\":\"300000 lbf/in\","
    "\"damping_min\":\"500 N*s/m\",\"max_displacement_amplification\":1.3}}}";

static const char *const SHOCK_KEYS[] = {"field", "subs", "frequency", "operating", "design", NULL};

/* an "at" value: a length in [0, L] or "bit" (-1); absent: "bit" */
static int get_at(const json_t *obj, double L, api_path *p, double *at, api_error *err)
{
	const json_t *a = json_object_get(obj, "at");
	if (!a || (json_is_string(a) && strcmp(json_string_value(a), "bit") == 0)) {
		*at = -1;
		return 0;
	}
	return api_get_quantity(obj, "at", API_DIM_LENGTH, API_P_REQUIRED, 0, L, 0, p, at, NULL, err);
}

int api_shock_normalise(const api_kind *k, const api_model *model, const json_t *params, json_t **canon,
			api_error *err)
{
	static const char *const k_sub[] = {"name", "stiffness", "damping", "at", NULL};
	static const char *const k_op[] = {"rpm_min", "rpm_max", "order", "band_points", NULL};
	static const char *const k_des[] = {"stiffness_min",
					    "stiffness_max",
					    "damping_min",
					    "damping_max",
					    "max_displacement_amplification",
					    "at",
					    NULL};
	api_path p;
	eng_field f;
	double lo, hi, L = eng_model_length(&model->m);
	int n;
	json_t *c = NULL, *subs = NULL;
	*canon = NULL;
	api_path_init(&p, "params");
	if (!params) {
		api_error_set(err, 422, "missing_field", "params", "params is required (frequency, subs)");
		return -1;
	}
	if (api_check_object(params, SHOCK_KEYS, &p, err) != 0 ||
	    get_field(params, &p, k->name, &f, err) != 0 ||
	    get_grid(params, "frequency", &p, &lo, &hi, &n, err) != 0)
		return -1;
	api_dim ks = f == ENG_FIELD_AXIAL ? API_DIM_STIFFNESS : API_DIM_ROT_STIFFNESS;
	api_dim cs = f == ENG_FIELD_AXIAL ? API_DIM_DAMPING : API_DIM_ROT_DAMPING;
	if (!(c = json_pack("{s:s,s:o}", "field", FIELDS[f == ENG_FIELD_AXIAL ? 0 : 1], "frequency",
			    grid_json(lo, hi, n))))
		goto oom;
	if (!(subs = json_array()) || json_object_set_new(c, "subs", subs) != 0)
		goto oom;
	const json_t *sv = json_object_get(params, "subs");
	if (sv) {
		size_t old = api_path_key(&p, "subs");
		if (!json_is_array(sv) || json_array_size(sv) > SHOCK_MAX_SUBS) {
			api_error_set(err, 422, json_is_array(sv) ? "limit_exceeded" : "invalid_value", p.s,
				      "%s must be an array of at most %d subs", p.s, SHOCK_MAX_SUBS);
			goto fail;
		}
		for (size_t i = 0; i < json_array_size(sv); i++) {
			const json_t *s = json_array_get(sv, i);
			size_t o2 = api_path_index(&p, i);
			const char *name;
			char defname[32];
			double kk, cc, at;
			snprintf(defname, sizeof defname, "sub%zu", i + 1);
			if (api_check_object(s, k_sub, &p, err) != 0 ||
			    api_get_string(s, "name", defname, API_MAX_NAME_CHARS, &p, &name, err) != 0 ||
			    api_get_quantity(s, "stiffness", ks, API_P_REQUIRED | API_P_LO_OPEN, 0, API_MAX_MAGNITUDE, 0, &p, &kk, NULL, err) != 0 ||
			    api_get_quantity(s, "damping", cs, 0, 0, API_MAX_MAGNITUDE, 0, &p, &cc, NULL, err) != 0 ||
			    get_at(s, L, &p, &at, err) != 0)
				goto fail;
			api_path_pop(&p, o2);
			json_t *row = json_pack("{s:s,s:f,s:f,s:o}", "name", name, "stiffness", kk, "damping",
						cc, "at", at < 0 ? json_string("bit") : json_real(at));
			if (!row || json_array_append_new(subs, row) != 0)
				goto oom;
		}
		api_path_pop(&p, old);
	}
	const json_t *ov = json_object_get(params, "operating");
	double rmin = 0, rmax = 0, order = 1;
	int bp = 200;
	if (ov) {
		size_t old = api_path_key(&p, "operating");
		if (api_check_object(ov, k_op, &p, err) != 0 ||
		    api_get_quantity(ov, "rpm_min", API_DIM_FREQUENCY, API_P_REQUIRED, 0, RSP_MAX_FREQUENCY_HZ, 0, &p, &rmin, NULL, err) != 0 ||
		    api_get_quantity(ov, "rpm_max", API_DIM_FREQUENCY, API_P_REQUIRED | API_P_LO_OPEN, 0, RSP_MAX_FREQUENCY_HZ, 0, &p, &rmax, NULL, err) != 0 ||
		    api_get_quantity(ov, "order", API_DIM_NONE, API_P_LO_OPEN, 0, 100, 1, &p, &order, NULL, err) != 0 ||
		    api_get_int(ov, "band_points", 200, 3, SHOCK_MAX_BAND_POINTS, &p, &bp, err) != 0)
			goto fail;
		if (rmax < rmin) {
			size_t o2 = api_path_key(&p, "rpm_max");
			api_error_set(err, 422, "invalid_value", p.s, "%s must not be below rpm_min", p.s);
			api_path_pop(&p, o2);
			goto fail;
		}
		api_path_pop(&p, old);
		/* a frequency quantity is Hz in SI: rpm_min "60 rpm" arrives as 1 Hz and the canonical
		 * form keeps it under its own name, in Hz, so that it validates back to itself */
		if (json_object_set_new(c, "operating",
					json_pack("{s:f,s:f,s:f,s:i}", "rpm_min", rmin, "rpm_max", rmax,
						  "order", order, "band_points", bp)) != 0)
			goto oom;
	}
	const json_t *dv = json_object_get(params, "design");
	if (dv) {
		size_t old = api_path_key(&p, "design");
		double kmin, kmax, cmin, cmax, lim, at;
		if (!ov) {
			api_error_set(
			    err, 422, "missing_field", "params.operating",
			    "params.operating is required with params.design (the band to optimise over)");
			goto fail;
		}
		if (api_check_object(dv, k_des, &p, err) != 0 ||
		    api_get_quantity(dv, "stiffness_min", ks, API_P_REQUIRED | API_P_LO_OPEN, 0, API_MAX_MAGNITUDE, 0, &p, &kmin, NULL, err) != 0 ||
		    api_get_quantity(dv, "stiffness_max", ks, API_P_REQUIRED | API_P_LO_OPEN, 0, API_MAX_MAGNITUDE, 0, &p, &kmax, NULL, err) != 0 ||
		    api_get_quantity(dv, "damping_min", cs, 0, 0, API_MAX_MAGNITUDE, 0, &p, &cmin, NULL, err) != 0 ||
		    api_get_quantity(dv, "damping_max", cs, 0, 0, API_MAX_MAGNITUDE, cmin, &p, &cmax, NULL, err) != 0 ||
		    api_get_quantity(dv, "max_displacement_amplification", API_DIM_NONE, API_P_REQUIRED | API_P_LO_OPEN, 0, 1e6, 0, &p, &lim, NULL, err) != 0 ||
		    get_at(dv, L, &p, &at, err) != 0)
			goto fail;
		if (!(kmax > kmin) || cmax < cmin || (cmax > cmin && !(cmin > 0))) {
			api_error_set(
			    err, 422, "invalid_value", p.s,
			    "%s: stiffness_min < stiffness_max is required, and a damping range needs "
			    "0 < damping_min <= damping_max",
			    p.s);
			goto fail;
		}
		api_path_pop(&p, old);
		if (json_object_set_new(c, "design",
					json_pack("{s:f,s:f,s:f,s:f,s:f,s:o}", "stiffness_min", kmin,
						  "stiffness_max", kmax, "damping_min", cmin, "damping_max",
						  cmax, "max_displacement_amplification", lim, "at",
						  at < 0 ? json_string("bit") : json_real(at))) != 0)
			goto oom;
	}
	*canon = c;
	return 0;
oom:
	oom_error(err, k->name);
fail:
	json_decref(c);
	return -1;
}

/* Per sub: the grid and band points (1.5e-6 s per point and node); the design: ~60 band
 * evaluations (1-D) or ~400 (2-D), each band_points points. Factor 3 of margin. */
double api_shock_cost(const api_kind *k, const api_model *model, const json_t *canon)
{
	double lo, hi;
	int n;
	(void)k;
	grid_of(canon, "frequency", &lo, &hi, &n);
	double subs = (double)json_array_size(json_object_get(canon, "subs")) + 1;
	const json_t *op = json_object_get(canon, "operating"), *d = json_object_get(canon, "design");
	double bp = op ? (double)json_integer_value(json_object_get(op, "band_points")) : 0;
	double evals = 0;
	if (d)
		evals = json_number_value(json_object_get(d, "damping_max")) >
				json_number_value(json_object_get(d, "damping_min"))
			    ? 400
			    : 60;
	return 1e-3 + 4.5e-6 * model_nodes(model) * (subs * (n + bp + 40) + evals * (bp + 40));
}

static double at_of(const json_t *v)
{
	return json_is_string(v) ? -1 : json_number_value(v);
}

static json_t *summary_json(const eng_shock_summary *s)
{
	return json_pack("{s:f,s:f,s:f,s:f,s:f,s:f,s:f,s:f,s:f,s:f}", "displacement_amplification_peak",
			 s->displacement_ratio_peak, "displacement_amplification_rms",
			 s->displacement_ratio_rms, "force_ratio_peak", s->force_ratio_peak,
			 "force_ratio_rms", s->force_ratio_rms, "first_frequency_hz", s->first_frequency_hz,
			 "first_frequency_without_hz", s->first_frequency_without_hz, "peak_displacement_hz",
			 s->with.peak_displacement_hz, "peak_force_hz", s->with.peak_force_hz,
			 "peak_bit_displacement", s->with.peak_displacement, "peak_bit_force",
			 s->with.peak_force);
}

int api_shock_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
		api_error *err)
{
	const api_model *model = ctx->model;
	const eng_control *ctl = ctx->ctl;
	eng_field f = canon_field(canon);
	int ax = f == ENG_FIELD_AXIAL;
	double lo, hi;
	int n, rc = -1, st;
	const json_t *subs = json_object_get(canon, "subs"), *op = json_object_get(canon, "operating");
	const json_t *dz = json_object_get(canon, "design");
	int ns = (int)json_array_size(subs);
	eng_shock_candidate *cand = calloc((size_t)(ns ? ns : 1), sizeof *cand);
	double *fr = NULL;
	eng_shock_result *r = NULL;
	json_t *res = NULL, *cases = NULL;
	*result = NULL;
	grid_of(canon, "frequency", &lo, &hi, &n);
	fr = malloc(sizeof(double) * (size_t)n);
	if (!cand || !fr) {
		oom_error(err, k->name);
		goto out;
	}
	for (int i = 0; i < n; i++)
		fr[i] = lo + (hi - lo) * i / (n - 1);
	for (int i = 0; i < ns; i++) {
		const json_t *s = json_array_get(subs, (size_t)i);
		snprintf(cand[i].name, sizeof cand[i].name, "%s",
			 json_string_value(json_object_get(s, "name")));
		cand[i].stiffness = json_number_value(json_object_get(s, "stiffness"));
		cand[i].damping = json_number_value(json_object_get(s, "damping"));
		cand[i].at = at_of(json_object_get(s, "at"));
	}
	/* the band in Hz of excitation: order x rotation frequency; the engine takes rpm */
	double order = op ? json_number_value(json_object_get(op, "order")) : 1;
	double rmin = op ? 60 * json_number_value(json_object_get(op, "rpm_min")) : 0;
	double rmax = op ? 60 * json_number_value(json_object_get(op, "rpm_max")) : 0;
	int bp = op ? (int)json_integer_value(json_object_get(op, "band_points")) : 0;
	eng_shock_params sp = {f, ns, cand, n, fr, rmin, rmax, order, bp};
	if ((st = eng_shock_evaluate(&model->m, &sp, ctl, &r))) {
		api_error_engine(err, st, k->name);
		goto out;
	}
	if (!(cases = json_array()))
		goto oom;
	for (int i = 0; i < r->ncases; i++) {
		const eng_shock_case *cs = &r->cases[i];
		json_t *row = json_pack("{s:s,s:o,s:o,s:o}", "name", cs->name, "frequency_hz", api_json_doubles(fr, n, 1.0),
					"bit_displacement", api_json_doubles(cs->bit_displacement, n, 1.0), "bit_force",
					api_json_doubles(cs->bit_force, n, 1.0));
		if (!row || json_array_append_new(cases, row) != 0)
			goto oom;
		if (i > 0 && (json_object_set_new(row, "stiffness", json_real(cs->stiffness)) != 0 ||
			      json_object_set_new(row, "damping", json_real(cs->damping)) != 0 ||
			      json_object_set_new(row, "at_m", json_real(cs->at)) != 0))
			goto oom;
		if (i > 0 && op && json_object_set_new(row, "summary", summary_json(&cs->summary)) != 0)
			goto oom;
	}
	res = json_pack("{s:s,s:o}", "field", ax ? "axial" : "torsional", "cases", cases);
	cases = NULL;
	if (!res)
		goto oom;
	if (op && json_object_set_new(res, "band_hz", json_pack("[f,f]", r->band_lo_hz, r->band_hi_hz)) != 0)
		goto oom;
	if (dz) {
		eng_shock_design_params dp = {
		    f,
		    json_number_value(json_object_get(dz, "stiffness_min")),
		    json_number_value(json_object_get(dz, "stiffness_max")),
		    json_number_value(json_object_get(dz, "damping_min")),
		    json_number_value(json_object_get(dz, "damping_max")),
		    at_of(json_object_get(dz, "at")),
		    rmin,
		    rmax,
		    order,
		    bp,
		    json_number_value(json_object_get(dz, "max_displacement_amplification")),
		    0,
		    0};
		eng_shock_design_result dr;
		if ((st = eng_shock_design(&model->m, &dp, ctl, &dr))) {
			api_error_engine(err, st, k->name);
			goto out;
		}
		json_t *d = json_pack("{s:b,s:f,s:f,s:i,s:o}", "feasible", dr.feasible, "stiffness",
				      dr.stiffness, "damping", dr.damping, "evaluations", dr.evaluations,
				      "summary", summary_json(&dr.summary));
		if (!d || json_object_set_new(res, "design", d) != 0)
			goto oom;
	}
	json_t *units =
	    json_pack("{s:s,s:s,s:s,s:s,s:s}", "frequency_hz", "Hz", "bit_displacement",
		      ax ? "m/N (constant bit force)" : "rad/(N*m) (constant bit torque)", "bit_force",
		      ax ? "N/m (constant bit displacement)" : "N*m/rad (constant bit angle)", "stiffness",
		      ax ? "N/m" : "N*m/rad", "damping", ax ? "N*s/m" : "N*m*s/rad");
	if (!units || json_object_set_new(res, "units", units) != 0)
		goto oom;
	*result = res;
	res = NULL;
	rc = 0;
	goto out;
oom:
	oom_error(err, k->name);
out:
	json_decref(cases);
	json_decref(res);
	eng_shock_result_free(r);
	free(cand);
	free(fr);
	return rc;
}

int api_shock_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err)
{
	const json_t *cases = json_object_get(result, "cases");
	if (!json_is_array(cases) || json_array_size(cases) < 1) {
		api_error_set(err, 422, "invalid_value", "cases", "the result has no cases");
		return -1;
	}
	const json_t *fr = json_object_get(json_array_get(cases, 0), "frequency_hz");
	api_buf_printf(b, "frequency_hz");
	for (size_t j = 0; j < json_array_size(cases); j++) {
		const char *nm = json_string_value(json_object_get(json_array_get(cases, j), "name"));
		api_buf_printf(b, ",%s_bit_displacement,%s_bit_force", nm ? nm : "?", nm ? nm : "?");
	}
	api_buf_printf(b, "\n");
	for (size_t i = 0; i < json_array_size(fr) && !b->failed; i++) {
		api_buf_printf(b, "%.12g", json_number_value(json_array_get(fr, i)));
		for (size_t j = 0; j < json_array_size(cases); j++) {
			const json_t *cj = json_array_get(cases, j);
			api_buf_printf(
			    b, ",%.12g,%.12g",
			    json_number_value(json_array_get(json_object_get(cj, "bit_displacement"), i)),
			    json_number_value(json_array_get(json_object_get(cj, "bit_force"), i)));
		}
		api_buf_printf(b, "\n");
	}
	if (b->failed) {
		api_error_set(err, 500, "engine_error", "", "%s: the table is too large", k->name);
		return -1;
	}
	return 0;
}

/* ---- identify.surface ------------------------------------------------------------------ *
 * Like identify.whirl, the run needs the uploads directory, which the kind table's run
 * signature does not carry: the job runner calls api_identify_surface_run_upload with it
 * (api_identify_surface_run, the table's plain run, can only refuse). The declarations are in
 * kinds.h. */

#define SURF_MAX_JITTER		 0.01 /* sample-interval spread accepted in the time column */

const char api_identify_surface_schema[] =
    "{\"$schema\":\"https://json-schema.org/draft/2020-12/schema\",\"type\":\"object\","
    "\"additionalProperties\":false,\"required\":[\"upload\",\"channels\",\"sensor\"],\"properties\":{"
    "\"upload\":{\"type\":\"string\",\"description\":\"id of an uploaded CSV or LAS log\"},"
    "\"field\":{\"enum\":[\"axial\",\"torsional\"],\"default\":\"axial\",\"description\":\"axial: "
    "force (tension) and displacement; torsional: torque and angle\"},"
    "\"sensor\":{\"type\":\"string\",\"description\":\"name of the model's sensor component where "
    "the log was recorded\"},"
    "\"channels\":{\"type\":\"object\",\"additionalProperties\":false,\"required\":[\"time\",\"force\"],"
    "\"properties\":{\"time\":{\"type\":\"string\"},\"force\":{\"type\":\"string\",\"description\":"
    "\"tension (axial) or transmitted torque (torsional) at the sensor\"},"
    "\"displacement\":{\"type\":\"string\"},\"acceleration\":{\"type\":\"string\"},"
    "\"units\":{\"type\":\"object\",\"additionalProperties\":{\"type\":\"string\"},\"description\":"
    "\"unit per role when the log is not in SI and its header gives none\"}}}}}";

const char api_identify_surface_example[] =
    "{\"kind\":\"identify.surface\",\"model\":{"
    "\"material\":{\"youngs_modulus\":\"210 GPa\",\"density\":\"7800 kg/m3\"},"
    "\"sections\":[{\"name\":\"dp\",\"length\":\"400 m\",\"outer_diameter\":\"5 in\","
    "\"inner_diameter\":\"2.8 in\"},{\"name\":\"dc\",\"length\":\"120 m\",\"outer_diameter\":\"8 in\","
    "\"inner_diameter\":\"2.8 in\"}],"
    "\"components\":[{\"type\":\"sensor\",\"name\":\"surface\",\"at\":\"10 m\"}],"
    "\"top\":{\"axial\":{\"mass\":\"23765 kg\",\"stiffness\":\"1e7 N/m\",\"damping\":\"40000 N*s/m\"}},"
    "\"damping\":{\"model\":\"viscous\",\"coefficient\":\"100 N*s/m2\"}},"
    "\"params\":{\"upload\":\"0123abcd\",\"sensor\":\"surface\",\"channels\":{\"time\":\"t\","
    "\"force\":\"hookload\",\"acceleration\":\"acc\",\"units\":{\"force\":\"kN\"}}}}";

static const char *const SURF_ROLES[] = {"time", "force", "displacement", "acceleration", NULL};

static api_dim surf_dim(eng_field f, int role)
{
	int ax = f == ENG_FIELD_AXIAL;
	switch (role) {
	case 0:
		return API_DIM_TIME;
	case 1:
		return ax ? API_DIM_FORCE : API_DIM_TORQUE;
	case 2:
		return ax ? API_DIM_LENGTH : API_DIM_ANGLE;
	default:
		return ax ? API_DIM_ACCELERATION : API_NDIM; /* no angular acceleration unit: SI only */
	}
}

/* factor of unit for role (NULL or "": 1); 0 with *factor, or -1 with err at path */
static int surf_factor(eng_field f, int role, const char *unit, const char *path, double *factor,
		       api_error *err)
{
	*factor = 1;
	if (!unit || !*unit)
		return 0;
	api_dim d = surf_dim(f, role), found;
	if (d == API_NDIM) {
		if (strcmp(unit, "rad/s2") == 0)
			return 0;
		api_error_set(err, 422, "unknown_unit", path,
			      "%s: an angular acceleration is read in rad/s2 only (got \"%s\")", path, unit);
		return -1;
	}
	int rc = api_unit_lookup(unit, d, factor, &found);
	if (rc == 0)
		return 0;
	api_error_set(err, 422, rc > 0 ? "wrong_dimension" : "unknown_unit", path,
		      "%s: \"%s\" is not a unit of %s (%s)", path, unit, api_dim_name(d), api_dim_units(d));
	return -1;
}

int api_identify_surface_normalise(const api_kind *k, const api_model *model, const json_t *params,
				   json_t **canon, api_error *err)
{
	static const char *const keys[] = {"upload", "field", "sensor", "channels", NULL};
	static const char *const ch_keys[] = {"time", "force", "displacement", "acceleration", "units", NULL};
	api_path p;
	eng_field f;
	const char *upload, *sensor, *col;
	json_t *c = NULL, *ch = NULL, *un = NULL;
	*canon = NULL;
	api_path_init(&p, "params");
	if (!params) {
		api_error_set(err, 422, "missing_field", "params.upload",
			      "params.upload, params.sensor and params.channels are required");
		return -1;
	}
	if (api_check_object(params, keys, &p, err) != 0 || get_field(params, &p, k->name, &f, err) != 0 ||
	    api_get_string(params, "upload", NULL, API_MAX_UPLOAD_ID_CHARS, &p, &upload, err) != 0 ||
	    api_get_string(params, "sensor", NULL, API_MAX_NAME_CHARS, &p, &sensor, err) != 0)
		return -1;
	int id_ok = upload[0] != '\0' && upload[0] != '.';
	for (const char *q = upload; *q && id_ok; q++)
		id_ok = (*q >= 'a' && *q <= 'z') || (*q >= 'A' && *q <= 'Z') || (*q >= '0' && *q <= '9') ||
			*q == '-' || *q == '_' || *q == '.';
	if (!id_ok) {
		api_error_set(err, 422, "invalid_value", "params.upload",
			      "params.upload must be an upload id (letters, digits, '-', '_', '.')");
		return -1;
	}
	/* the sensor: a sensor component of the model with string below it */
	int found = -1;
	for (int i = 0; i < model->m.ncomponents; i++)
		if (model->m.components[i].type == ENG_COMP_SENSOR &&
		    strcmp(model->m.components[i].name, sensor) == 0)
			found = i;
	if (found < 0) {
		api_error_set(err, 422, "invalid_value", "params.sensor",
			      "params.sensor \"%s\" names no sensor component of the model (add {\"type\": "
			      "\"sensor\", \"name\": \"%s\", \"at\": ...} to model.components)",
			      sensor, sensor);
		return -1;
	}
	if (!(model->m.components[found].at < eng_model_length(&model->m))) {
		api_error_set(err, 422, "invalid_value", "params.sensor",
			      "params.sensor \"%s\" is at the bit: there is no string between it and the bit",
			      sensor);
		return -1;
	}
	const json_t *chv = json_object_get(params, "channels");
	size_t old = api_path_key(&p, "channels");
	if (!chv) {
		api_error_set(err, 422, "missing_field", p.s, "%s is required", p.s);
		goto fail;
	}
	if (api_check_object(chv, ch_keys, &p, err) != 0)
		goto fail;
	int hd = json_object_get(chv, "displacement") != NULL,
	    ha = json_object_get(chv, "acceleration") != NULL;
	if (hd == ha) {
		api_error_set(err, 422, hd ? "invalid_value" : "missing_field", p.s,
			      "%s needs exactly one of displacement and acceleration", p.s);
		goto fail;
	}
	if (!(c = json_pack("{s:s,s:s,s:s}", "upload", upload, "field", FIELDS[f == ENG_FIELD_AXIAL ? 0 : 1],
			    "sensor", sensor)) ||
	    !(ch = json_object()) || json_object_set_new(c, "channels", ch) != 0)
		goto oom;
	for (int r = 0; r < 4; r++) {
		if ((r == 2 && !hd) || (r == 3 && !ha))
			continue;
		if (api_get_string(chv, SURF_ROLES[r], NULL, API_LOG_MAX_NAME_CHARS, &p, &col, err) != 0)
			goto fail;
		if (json_object_set_new(ch, SURF_ROLES[r], json_string(col)) != 0)
			goto oom;
	}
	const json_t *uv = json_object_get(chv, "units");
	if (uv) {
		const char *key;
		json_t *val;
		size_t o2 = api_path_key(&p, "units");
		if (api_check_object(uv, SURF_ROLES, &p, err) != 0)
			goto fail;
		if (!(un = json_object()) || json_object_set_new(ch, "units", un) != 0)
			goto oom;
		json_object_foreach((json_t *)uv, key, val)
		{
			int r = 0;
			while (SURF_ROLES[r] && strcmp(SURF_ROLES[r], key) != 0)
				r++;
			size_t o3 = api_path_key(&p, key);
			double fac;
			if (!json_is_string(val) || json_string_length(val) > API_MAX_STRING_CHARS) {
				api_error_set(err, 422, "invalid_value", p.s, "%s must be a unit string",
					      p.s);
				goto fail;
			}
			if (surf_factor(f, r, json_string_value(val), p.s, &fac, err) != 0)
				goto fail;
			api_path_pop(&p, o3);
			if (json_object_set_new(un, key, json_string(json_string_value(val))) != 0)
				goto oom;
		}
		api_path_pop(&p, o2);
	}
	api_path_pop(&p, old);
	*canon = c;
	return 0;
oom:
	oom_error(err, k->name);
fail:
	json_decref(c);
	return -1;
}

/* Reading costs ~1 us per sample and column, the FFTs of twice the record ~0.2 us per
 * sample, the 2x2 condensation ~1e-6 s per frequency and node; the record length is not known
 * before the run, so the estimate takes the reader's row cap scaled as identify.whirl does. */
double api_identify_surface_cost(const api_kind *k, const api_model *model, const json_t *canon)
{
	(void)k;
	(void)canon;
	double rows = (double)API_LOG_MAX_ROWS / 4.0;
	return 1e-2 + rows * (3e-6 + 1e-6 * model_nodes(model));
}

int api_identify_surface_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
			     api_error *err)
{
	const api_model *model = ctx->model;
	const char *uploads_dir = ctx->uploads_dir;
	const eng_control *ctl = ctx->ctl;
	eng_field f = canon_field(canon);
	const json_t *ch = json_object_get(canon, "channels"), *units = json_object_get(ch, "units");
	const char *sensor = json_string_value(json_object_get(canon, "sensor"));
	const char *names[3], *paths[3];
	static const char *const role_path[4] = {"params.channels.time", "params.channels.force",
						 "params.channels.displacement",
						 "params.channels.acceleration"};
	int roles[3] = {0, 1, json_object_get(ch, "displacement") ? 2 : 3};
	double *data[3] = {NULL, NULL, NULL};
	char file[1024];
	size_t nrows = 0;
	api_log_info info;
	eng_chain *below = NULL;
	eng_surface_result *r = NULL;
	json_t *res = NULL;
	int rc = -1, st;
	*result = NULL;
	memset(&info, 0, sizeof info);
	if (!uploads_dir) {
		api_error_set(err, 500, "engine_error", "", "%s: no uploads directory", k->name);
		return -1;
	}
	snprintf(file, sizeof file, "%s/%s", uploads_dir,
		 json_string_value(json_object_get(canon, "upload")));
	/* an id that names no upload is the request's fault (422 at params.upload), not an I/O
	 * failure of the server */
	struct stat sb;
	if (stat(file, &sb) != 0 || !S_ISREG(sb.st_mode)) {
		api_error_set(err, 422, "invalid_value", "params.upload",
			      "params.upload \"%s\" names no uploaded log (POST it to /api/v1/uploads first)",
			      json_string_value(json_object_get(canon, "upload")));
		goto out;
	}
	for (int i = 0; i < 3; i++) {
		names[i] = json_string_value(json_object_get(ch, SURF_ROLES[roles[i]]));
		paths[i] = role_path[roles[i]];
	}
	if (api_log_read_columns(file, 3, names, paths, 0, data, &nrows, &info, err) != 0)
		goto out;
	if (nrows < 4) {
		api_error_set(err, 422, "invalid_log", "params.upload",
			      "%s: the log has %zu rows; at least 4 are needed", k->name, nrows);
		goto out;
	}
	/* units: the request's per role, else the log header's, else SI */
	for (int i = 0; i < 3; i++) {
		const char *u = json_string_value(json_object_get(units, SURF_ROLES[roles[i]]));
		if (!u)
			for (int j = 0; j < info.ncolumns; j++)
				if (strcasecmp(info.columns[j].name, names[i]) == 0)
					u = info.columns[j].unit;
		double fac;
		if (surf_factor(f, roles[i], u, paths[i], &fac, err) != 0)
			goto out;
		for (size_t j = 0; j < nrows; j++)
			data[i][j] *= fac;
	}
	/* uniform sampling, within SURF_MAX_JITTER of the mean step */
	double t0 = data[0][0], dt = (data[0][nrows - 1] - t0) / (double)(nrows - 1);
	if (!(dt > 0)) {
		api_error_set(err, 422, "invalid_log", "params.channels.time",
			      "%s: the time column must increase", k->name);
		goto out;
	}
	for (size_t j = 1; j < nrows; j++) {
		double h = data[0][j] - data[0][j - 1];
		if (fabs(h - dt) > SURF_MAX_JITTER * dt) {
			api_error_set(
			    err, 422, "invalid_log", "params.channels.time",
			    "%s: the log must be uniformly sampled (row %zu: step %.6g s, mean %.6g s)",
			    k->name, j + 1, h, dt);
			goto out;
		}
	}
	double at = 0;
	for (int i = 0; i < model->m.ncomponents; i++)
		if (model->m.components[i].type == ENG_COMP_SENSOR &&
		    strcmp(model->m.components[i].name, sensor) == 0)
			at = model->m.components[i].at;
	if ((st = eng_surface_bar_chain_alloc(&model->m, f, at, &below))) {
		api_error_engine(err, st, k->name);
		goto out;
	}
	eng_surface_signals sg = {(int)nrows, dt, data[1], data[2],
				  roles[2] == 2 ? ENG_QTY_DISPLACEMENT : ENG_QTY_ACCELERATION};
	if (nrows > (size_t)RSP_MAX_OUTPUT_SAMPLES * 20) {
		api_error_set(err, 422, "limit_exceeded", "params.upload",
			      "%s: at most %d rows are identified", k->name, RSP_MAX_OUTPUT_SAMPLES * 20);
		goto out;
	}
	if ((st = eng_surface_identify(below, f, &sg, ctl, &r))) {
		api_error_engine(err, st, k->name);
		goto out;
	}
	for (int i = 0; i < r->n; i++)
		r->time_s[i] += t0;
	/* the wave travel time from the sensor to the bit: the last one before the record's end
	 * needs data after it (zero-padded), so it is flagged */
	double travel = 0, x = 0;
	for (int i = 0; i < model->m.nsections; i++) {
		const eng_section *s = &model->m.sections[i];
		double top = x, bot = x + s->length;
		x = bot;
		if (bot <= at)
			continue;
		double len = bot - fmax(top, at);
		double mod = f == ENG_FIELD_AXIAL ? s->material.youngs_modulus : s->material.shear_modulus;
		travel += len / sqrt(mod / s->material.density);
	}
	res = json_pack(
	    "{s:s,s:s,s:f,s:o,s:o,s:o,s:f,s:f,s:I,s:f,s:{s:s,s:s,s:s}}", "field",
	    FIELDS[f == ENG_FIELD_AXIAL ? 0 : 1], "sensor", sensor, "sensor_at_m", at, "time_s",
	    api_json_doubles(r->time_s, r->n, 1.0), "bit_force", api_json_doubles(r->bit_force, r->n, 1.0), "bit_displacement",
	    api_json_doubles(r->bit_displacement, r->n, 1.0), "dt_s", dt, "df_hz", r->df_hz, "nfft", (json_int_t)r->nfft,
	    "reliable_until_s", t0 + dt * (double)(nrows - 1) - travel, "units", "time_s", "s", "bit_force",
	    f == ENG_FIELD_AXIAL ? "N, external force on the bit, positive down"
				 : "N*m, external torque on the bit, positive in the sense of rotation",
	    "bit_displacement", f == ENG_FIELD_AXIAL ? "m, positive down" : "rad");
	if (!res) {
		oom_error(err, k->name);
		goto out;
	}
	*result = res;
	rc = 0;
out:
	for (int i = 0; i < 3; i++)
		free(data[i]);
	api_log_info_free(&info);
	eng_chain_free(below);
	eng_surface_result_free(r);
	return rc;
}

int api_identify_surface_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err)
{
	static const char *const cols[] = {"time_s", "bit_force", "bit_displacement"};
	return arrays_csv(result, 3, cols, b, k->name, err);
}
