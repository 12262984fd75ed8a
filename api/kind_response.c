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

const api_param api_response_frequency_params[] = {
    API_BAR_FIELD_ROW("axial (force in, axial motion out) or torsional (torque in, rotation out)"),
    {"input", API_P_OBJECT, API_DIM_NONE, API_P_REQUIRED, 0, 0, 0, NULL, api_bar_point_rows, API_P_NOWHERE,
     "where the force or torque is applied"},
    {"output", API_P_OBJECT, API_DIM_NONE, API_P_REQUIRED, 0, 0, 0, NULL, api_bar_output_rows, API_P_NOWHERE,
     "where the response is taken"},
    API_BAR_QUANTITY_ROW,
    {"frequency", API_P_OBJECT, API_DIM_NONE, API_P_REQUIRED, 0, 0, 0, NULL, api_bar_grid_rows,
     API_P_NOWHERE, "the frequency grid"},
    API_PARAM_END};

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

int api_response_frequency_normalise(const api_kind *k, const api_model *model, const json_t *params,
				     json_t **canon, api_error *err)
{
	api_path p;
	*canon = NULL;
	api_path_init(&p, "params");
	if (!params) {
		api_error_set(err, 422, "missing_field", "params",
			      "params is required (input, output, frequency)");
		return -1;
	}
	return api_params_read_model(k->params, model, params, &p, canon, NULL, err);
}

/* Each point costs one condensation (or a banded solve for forces) over the chain's nodes:
 * ~2e-6 s per node and point measured on the build machine, with a factor 3 of margin. */
double api_response_frequency_cost(const api_kind *k, const api_model *model, const json_t *canon)
{
	double lo, hi;
	int n;
	(void)k;
	api_bar_grid_of(canon, "frequency", &lo, &hi, &n);
	/* bench/bench_cost.c: 0.4 us per frequency and node (6 us was 8.6 to 15x high) */
	return 1e-3 + 0.4e-6 * n * api_bar_model_nodes(model);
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

static const char *const EXC_TYPES[] = {"sine", "triangle", "pulse", "harmonics", "series", NULL};
enum { X_SINE = 1, X_TRI = 2, X_PULSE = 4, X_HARM = 8, X_SERIES = 16 }; /* bits of EXC_TYPES */

/* A row of the excitation that applies (and is required) for the types `when`. */
#define X_ONLY(when_, req_) {.when_on = "type", .on_words = EXC_TYPES, .when = (when_), .required_when = (req_)}
#define X_FORCE(when_, req_)                                                                                 \
	{.when_on = (when_) ? "type" : NULL, .on_words = EXC_TYPES, .when = (when_), .required_when = (req_),  \
	 .dim_on = "field", .dim_words = API_BAR_FIELDS, .dims = {API_DIM_FORCE, API_DIM_TORQUE}}
static const api_param_ext x_dur_pulse = X_ONLY(X_PULSE, X_PULSE), x_dur = X_ONLY(X_SINE | X_TRI | X_HARM, 0),
			   x_amp = X_FORCE(X_SINE | X_TRI | X_PULSE, X_SINE | X_TRI | X_PULSE),
			   x_freq = X_ONLY(X_SINE | X_TRI, X_SINE | X_TRI), x_phase = X_ONLY(X_SINE, 0),
			   x_harm = X_ONLY(X_HARM, X_HARM), x_series = X_ONLY(X_SERIES, X_SERIES),
			   x_h_amp = X_FORCE(0, 0);
#undef X_ONLY
#undef X_FORCE

/* A harmonic's order x rpm stays within the frequency cap. */
static int harmonic_check(const api_param *row, api_pctx *c, api_path *p, api_error *err)
{
	double order = json_number_value(json_object_get(c->canon, "order"));
	/* rpm is rev/min (an API_P_RPM row) */
	if (!(order * json_number_value(api_pctx_get(c, "rpm")) / 60.0 > RSP_MAX_FREQUENCY_HZ))
		return 0;
	api_error_set(err, 422, "limit_exceeded", p->s, "%s: order x rpm must be at most %g Hz", p->s,
		      RSP_MAX_FREQUENCY_HZ);
	return -1;
}
static const api_param_ext x_harmonic = {.check = harmonic_check};

static const api_param harmonic_rows[] = {
    {"order", API_P_QUANTITY, API_DIM_NONE, API_P_REQUIRED | API_P_LO_OPEN, 0, 1000, 0, NULL, NULL,
     API_P_NOWHERE, "multiple of the rotation speed (3 for a tricone bit)"},
    {"amplitude", API_P_QUANTITY, API_DIM_FORCE, API_P_REQUIRED | API_P_EXT, -API_MAX_MAGNITUDE,
     API_MAX_MAGNITUDE, 0, API_P_MORE(x_h_amp), NULL, API_P_NOWHERE, "a force (axial) or a torque (torsional)"},
    {"phase", API_P_QUANTITY, API_DIM_ANGLE, 0, -1e3, 1e3, 0, NULL, NULL, API_P_NOWHERE, "phase of the harmonic"},
    API_PARAM_END_CHECK(x_harmonic)};

static const api_param sample_row[] = {
    {"samples", API_P_NUMBER, API_DIM_NONE, API_P_HI_INVALID, -API_MAX_MAGNITUDE, API_MAX_MAGNITUDE, 0, NULL,
     NULL, API_P_NOWHERE, "a sample in N (axial) or N*m (torsional)"},
    API_PARAM_END};

#define XQ(key, dim, flags, lo, hi, ext, doc)                                                                \
	{key, API_P_QUANTITY, dim, (flags) | API_P_EXT, lo, hi, 0, API_P_MORE(ext), NULL, API_P_NOWHERE, doc}
static const api_param excitation_rows[] = {
    {"type", API_P_ENUM, API_DIM_NONE, API_P_REQUIRED, 0, API_MAX_STRING_CHARS, 0, EXC_TYPES, NULL,
     API_P_NOWHERE,
     "sine (amplitude, frequency, phase), triangle (amplitude, frequency), pulse (amplitude, duration), "
     "harmonics (rpm, harmonics[]), series (samples[], sample_dt)"},
    {"start", API_P_QUANTITY, API_DIM_TIME, 0, 0, RSP_MAX_WINDOW_S, 0, NULL, NULL, API_P_NOWHERE,
     "when the input starts"},
    XQ("duration", API_DIM_TIME, API_P_LO_OPEN, 0, RSP_MAX_WINDOW_S, x_dur_pulse, "length of the pulse"),
    XQ("duration", API_DIM_TIME, 0, 0, RSP_MAX_WINDOW_S, x_dur, "length of the input (0: to the end)"),
    XQ("amplitude", API_DIM_FORCE, 0, -API_MAX_MAGNITUDE, API_MAX_MAGNITUDE, x_amp,
       "a force (axial) or a torque (torsional)"),
    XQ("frequency", API_DIM_FREQUENCY, API_P_LO_OPEN, 0, RSP_MAX_FREQUENCY_HZ, x_freq, "of the sine or triangle"),
    XQ("phase", API_DIM_ANGLE, 0, -1e3, 1e3, x_phase, "of the sine"),
    XQ("rpm", API_DIM_FREQUENCY, API_P_LO_OPEN | API_P_RPM, 0, RSP_MAX_FREQUENCY_HZ * 60.0, x_harm,
       "the rotation speed: a bare number is rev/min (as the lateral kinds read it), or a frequency "
       "(\"2 Hz\"); canonical and echoed in rev/min"),
    {"harmonics", API_P_ARRAY, API_DIM_NONE, API_P_EXT | API_P_MISSING_INVALID | API_P_HI_INVALID, 1,
     ENG_RSP_MAX_HARMONICS, 0, API_P_MORE(x_harm), harmonic_rows, API_P_NOWHERE,
     "multiples of the rotation speed"},
    XQ("sample_dt", API_DIM_TIME, API_P_LO_OPEN, 0, RSP_MAX_WINDOW_S, x_series, "step of the samples"),
    {"samples", API_P_LIST, API_DIM_NONE, API_P_EXT | API_P_MISSING_INVALID, 1, RSP_MAX_SERIES, 0,
     API_P_MORE(x_series), sample_row, API_P_NOWHERE, "the input history, SI (N or N*m)"},
    API_PARAM_END};
#undef XQ

const api_param api_response_time_params[] = {
    API_BAR_FIELD_ROW("axial (force in, axial motion out) or torsional (torque in, rotation out)"),
    {"input", API_P_OBJECT, API_DIM_NONE, API_P_REQUIRED, 0, 0, 0, NULL, api_bar_point_rows, API_P_NOWHERE,
     "where the force or torque is applied"},
    {"output", API_P_OBJECT, API_DIM_NONE, API_P_REQUIRED, 0, 0, 0, NULL, api_bar_output_rows, API_P_NOWHERE,
     "where the response is taken"},
    API_BAR_QUANTITY_ROW,
    {"duration", API_P_QUANTITY, API_DIM_TIME, API_P_REQUIRED | API_P_LO_OPEN, 0, RSP_MAX_WINDOW_S, 0, NULL,
     NULL, API_P_NOWHERE, "output window from t = 0"},
    {"dt", API_P_QUANTITY, API_DIM_TIME, 0, 0, RSP_MAX_WINDOW_S, 0, NULL, NULL, API_P_NOWHERE,
     "output step; 0: min(duration/1000, 1/(20 x the excitation's bandwidth))"},
    {"tolerance", API_P_QUANTITY, API_DIM_NONE, 0, RSP_MIN_TOL, 0.1, 1e-3, NULL, NULL, API_P_NOWHERE,
     "relative RMS change allowed when the FFT period is doubled and its step halved"},
    {"excitation", API_P_OBJECT, API_DIM_NONE, API_P_REQUIRED, 0, 0, 0, NULL, excitation_rows, API_P_NOWHERE,
     "the input history"},
    API_PARAM_END};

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
	eng_excitation e;
	double *smp = NULL;
	*canon = NULL;
	api_path_init(&p, "params");
	if (!params) {
		api_error_set(err, 422, "missing_field", "params",
			      "params is required (input, output, excitation, duration)");
		return -1;
	}
	if (api_params_read_model(k->params, model, params, &p, canon, NULL, err) != 0)
		return -1;
	/* the output samples that duration and dt (or its default) give */
	double t_end = json_number_value(json_object_get(*canon, "duration"));
	double dt = json_number_value(json_object_get(*canon, "dt"));
	if (excitation_of(json_object_get(*canon, "excitation"), &e, &smp) != 0) {
		api_bar_oom(err, k->name);
		goto fail;
	}
	double dto = dt > 0 ? dt : fmin(t_end / 1000, 1.0 / (20 * eng_exc_bandwidth(&e)));
	free(smp);
	if (t_end / dto + 1 > RSP_MAX_OUTPUT_SAMPLES) {
		size_t old = api_path_key(&p, dt > 0 ? "dt" : "duration");
		api_error_set(
		    err, 422, "limit_exceeded", p.s,
		    "%s: duration / dt gives %.0f samples; at most %d are returned (a larger dt or a "
		    "shorter duration)",
		    p.s, t_end / dto + 1, RSP_MAX_OUTPUT_SAMPLES);
		api_path_pop(&p, old);
		goto fail;
	}
	return 0;
fail:
	json_decref(*canon);
	*canon = NULL;
	return -1;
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
	/* bench/bench_cost.c: 0.5 per FFT sample (5 was 6.7 to 9x high), 2 ms fixed */
	return 2e-3 + 0.5 * n * (1e-6 * api_bar_model_nodes(model) + 2e-7);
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
