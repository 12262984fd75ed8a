/* api/kind_identify_whirl.c: kind identify.whirl (thesis ch. 7): bit rotation speed, whirl
 * speed, whirl radius and regime from an uploaded downhole log, by accelerometers (sec. 7.3)
 * or contact sensors (sec. 7.4), over the whole log and in windows along it.
 *
 * No drillstring model: everything comes from the log and params. The log is read by the
 * streaming column reader (logfile.h) from the uploads folder of its api_run_ctx (the row
 * says API_KIND_UPLOADS); the upload id and its file are upload.h's.
 *
 * Canonical params: SI numbers (frequencies in Hz, angles in rad), defaults filled, channel
 * units kept as the unit strings the user gave (re-normalising them is the identity). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "filter.h"
#include "kinds.h"
#include "logfile.h"
#include "params.h"
#include "units.h"
#include "upload.h"
#include "whirlid.h"

/* Caps of this kind (they belong with the others in api/limits.h, and defer to it). */
#ifndef API_MAX_COLUMN_NAME_CHARS
#define API_MAX_COLUMN_NAME_CHARS API_LOG_MAX_NAME_CHARS /* as long as the log's own names */
#endif

const char api_identify_whirl_example[] =
    "{\"kind\":\"identify.whirl\",\"params\":{\"upload\":\"0123abcd\",\"method\":\"accelerometers\","
    "\"channels\":{\"time\":\"time\",\"ax1\":\"ax1\",\"ax2\":\"ax2\",\"ay\":\"ay\","
    "\"units\":{\"ax1\":\"g\",\"ax2\":\"g\",\"ay\":\"g\"}},"
    "\"accelerometer_radius\":\"100 mm\",\"lowpass\":\"50 Hz\",\"window\":\"2 s\"}}";

static int oom(api_error *err, const char *what)
{
	api_error_set(err, 500, "engine_error", "", "%s: out of memory", what);
	return -1;
}

static const char *const METHODS[] = {"accelerometers", "contact_sensors", NULL};
static const char *const accel_roles[3] = {"ax1", "ax2", "ay"};

/* Is the method contact_sensors (as read so far in c or an enclosing object)? */
static int is_contact(const api_pctx *c)
{
	const char *m = json_string_value(api_pctx_get(c, "method"));
	return m && strcmp(m, "contact_sensors") == 0;
}

/* params.upload is an upload id (upload.h), read back from the canonical object. */
static int upload_check(const api_param *row, api_pctx *c, api_path *p, api_error *err)
{
	const char *id;
	return api_upload_id_read(c->canon, p, &id, err);
}

/* A column row names a column: not "". */
static int column_check(const api_param *row, api_pctx *c, api_path *p, api_error *err)
{
	const char *name = json_string_value(json_object_get(c->canon, row->key));
	if (!name || *name)
		return 0;
	size_t old = api_path_key(p, row->key);
	api_error_set(err, 422, "invalid_value", p->s, "%s must name a column of the log", p->s);
	api_path_pop(p, old);
	return -1;
}

/* The accelerometers: required by their method, all three or none with contact_sensors. */
static int accels_check(const api_param *row, api_pctx *c, api_path *p, api_error *err)
{
	int naccel = 0;
	if (column_check(row, c, p, err) != 0)
		return -1;
	for (int r = 0; r < 3; r++)
		naccel += json_object_get(c->canon, accel_roles[r]) != NULL;
	if (naccel == 0 || naccel == 3)
		return 0;
	for (int r = 0; r < 3; r++)
		if (!json_object_get(c->canon, accel_roles[r])) {
			size_t old = api_path_key(p, accel_roles[r]);
			api_error_set(err, 422, "missing_field", p->s, "%s is required with the other accelerometer channels",
				      p->s);
			api_path_pop(p, old);
			break;
		}
	return -1;
}

/* channels.sensors: for contact_sensors only (and required by it), at distinct angles
 * modulo 2 pi (as the engine requires, checked here so that the request is refused before
 * it is queued): two sensors at one angle add no geometry to the circle of eq. 7.28. */
static int sensors_check(const api_param *row, api_pctx *c, api_path *p, api_error *err)
{
	const json_t *arr = json_object_get(c->canon, "sensors");
	size_t old = api_path_key(p, "sensors");
	int rc = -1;
	if (!is_contact(c) && arr) {
		api_error_set(err, 422, "invalid_value", p->s, "%s is for method contact_sensors", p->s);
		goto out;
	}
	if (is_contact(c) && !arr) {
		api_error_set(err, 422, "missing_field", p->s,
			      "%s must list between 3 and %d contact sensors {\"column\", \"angle\"} (three fix "
			      "the hole circle, eq. 7.24)",
			      p->s, ENG_WHIRLID_MAX_SENSORS);
		goto out;
	}
	for (size_t i = 0; i < json_array_size(arr); i++) {
		double ang = json_number_value(json_object_get(json_array_get(arr, i), "angle"));
		for (size_t j = 0; j < i; j++) {
			double prev = json_number_value(json_object_get(json_array_get(arr, j), "angle"));
			if (fabs(remainder(ang - prev, 2 * M_PI)) < 1e-6) {
				api_path_index(p, i);
				api_path_key(p, "angle");
				api_error_set(err, 422, "invalid_value", p->s,
					      "%s: the sensor is at the angle of sensors[%zu] (%.6g deg); the "
					      "angles must be distinct",
					      p->s, j, ang * 180 / M_PI);
				goto out;
			}
		}
	}
	rc = 0;
out:
	api_path_pop(p, old);
	return rc;
}

static const api_param_ext column_ext = {.check = column_check},
			   sensors_ext = {.check = sensors_check}, upload_ext = {.check = upload_check};

#define COLUMN(key, flags, ext, doc)                                                                         \
	{key, API_P_STRING, API_DIM_NONE, (flags) | API_P_EXT, 0, API_MAX_COLUMN_NAME_CHARS, 0, API_P_MORE(ext), \
	 NULL, API_P_NOWHERE, doc}
#define UNIT(key, dim)                                                                                       \
	{key, API_P_UNIT, dim, API_P_OPTIONAL, 1, API_MAX_STRING_CHARS, 0, NULL, NULL, API_P_NOWHERE,         \
	 "unit of the " key " column(s) when the log is not in SI"}
#define NOBOUND(key, type, dim, flags, doc)                                                                  \
	{key, type, dim, (flags) | API_P_NO_LO, 0, INFINITY, 0, NULL, NULL, API_P_NOWHERE, doc}

static const api_param sensor_rows[] = {
    COLUMN("column", API_P_REQUIRED, column_ext, "the sensor's column"),
    NOBOUND("angle", API_P_QUANTITY, API_DIM_ANGLE, API_P_REQUIRED, "alpha in the bit frame"), API_PARAM_END};

static const api_param unit_rows[] = {UNIT("time", API_DIM_TIME),
				      UNIT("ax1", API_DIM_ACCELERATION),
				      UNIT("ax2", API_DIM_ACCELERATION),
				      UNIT("ay", API_DIM_ACCELERATION),
				      UNIT("sensors", API_DIM_LENGTH),
				      API_PARAM_END};

/* The accelerometers are required by their method (required_when), optional otherwise. */
static const api_param_ext ax_ext = {.when_on = "method", .on_words = METHODS, .when = 3, .required_when = 1,
				     .check = column_check},
			   ay_ext = {.when_on = "method", .on_words = METHODS, .when = 3, .required_when = 1,
				     .check = accels_check};
static const api_param channel_rows[] = {
    COLUMN("time", API_P_REQUIRED, column_ext, "the time column"),
    COLUMN("ax1", API_P_OPTIONAL, ax_ext, "radial accelerometer at theta = 0, radius accelerometer_radius (eq. 7.8)"),
    COLUMN("ax2", API_P_OPTIONAL, ax_ext, "the opposite one, theta = 180 deg"),
    COLUMN("ay", API_P_OPTIONAL, ay_ext, "Y_b accelerometer at the bit axis (eq. 7.10b)"),
    {"sensors", API_P_ARRAY, API_DIM_NONE, API_P_OPTIONAL | API_P_EXT | API_P_HI_INVALID, 3,
     ENG_WHIRLID_MAX_SENSORS, 0, API_P_MORE(sensors_ext), sensor_rows, API_P_NOWHERE,
     "contact sensors (eq. 7.23)"},
    {"units", API_P_OBJECT, API_DIM_NONE, API_P_NULL_ABSENT, 0, 0, 0, NULL, unit_rows, API_P_NOWHERE,
     "unit per role (time, ax1, ax2, ay, sensors) when the log is not in SI: \"ms\", \"g\", \"mm\""},
    API_PARAM_END};
#undef COLUMN
#undef UNIT

/* The numbers a method needs. */
static int needed_check(const api_param *row, api_pctx *c, api_path *p, api_error *err)
{
	const json_t *ch = json_object_get(c->canon, "channels");
	int has = json_is_number(json_object_get(c->canon, row->key)), ax1 = json_object_get(ch, "ax1") != NULL;
	const char *why = NULL;
	if (has)
		return 0;
	if (strcmp(row->key, "accelerometer_radius") == 0 && ax1)
		why = "params.accelerometer_radius (R1 of eq. 7.8) is required with ax1 and ax2";
	else if (strcmp(row->key, "bit_radius") == 0 && is_contact(c))
		why = "params.bit_radius (R_b of eq. 7.23) is required by contact_sensors";
	else if (strcmp(row->key, "rotation_speed") == 0 && is_contact(c) && !ax1)
		why = "params.rotation_speed is required unless channels ax1, ax2 and ay give it (eq. 7.9)";
	if (!why)
		return 0;
	size_t old = api_path_key(p, row->key);
	api_error_set(err, 422, "missing_field", p->s, "%s", why);
	api_path_pop(p, old);
	return -1;
}

/* 0 when point i of the calibration continues the direction of points 0 and 1 in both
 * columns, else 1 (output turns back or repeats) or 2 (distance does). */
static int cal_turns(const json_t *oa, const json_t *da, size_t i)
{
	double so = json_real_value(json_array_get(oa, 1)) - json_real_value(json_array_get(oa, 0));
	double sd = json_real_value(json_array_get(da, 1)) - json_real_value(json_array_get(da, 0));
	double a = json_real_value(json_array_get(oa, i)) - json_real_value(json_array_get(oa, i - 1));
	double b = json_real_value(json_array_get(da, i)) - json_real_value(json_array_get(da, i - 1));
	return !(a * so > 0) ? 1 : !(b * sd > 0) ? 2 : 0;
}

/* The calibration (Fig. 7.1): output[] and distance[] of one length, strictly monotonic in
 * both (an output maps to one distance), as the engine requires; refused here, before the
 * job is queued. */
static int calibration_table_check(const api_param *row, api_pctx *c, api_path *p, api_error *err)
{
	const json_t *oa = json_object_get(c->canon, "output"), *da = json_object_get(c->canon, "distance");
	if (json_array_size(oa) != json_array_size(da)) {
		api_error_set(err, 422, "invalid_value", p->s,
			      "%s needs output[] and distance[] of the same length, 2 to %d points", p->s,
			      ENG_WHIRLID_MAX_CALIBRATION);
		return -1;
	}
	for (size_t i = 1; i < json_array_size(oa); i++) {
		int t = cal_turns(oa, da, i);
		if (!t)
			continue;
		size_t old = api_path_key(p, t == 1 ? "output" : "distance");
		api_path_index(p, i);
		api_error_set(err, 422, "invalid_value", p->s,
			      "%s: the calibration must be strictly monotonic in output and in distance (one "
			      "output, one distance, Fig. 7.1); it turns back or repeats at point %zu",
			      p->s, i);
		api_path_pop(p, old);
		return -1;
	}
	return 0;
}

/* The calibration is for contact sensors. */
static int calibration_check(const api_param *row, api_pctx *c, api_path *p, api_error *err)
{
	if (!json_is_object(json_object_get(c->canon, "calibration")) || is_contact(c))
		return 0;
	api_error_set(err, 422, "invalid_value", "params.calibration",
		      "params.calibration is for method contact_sensors");
	return -1;
}

/* The sensor columns take a unit only when they are distances (contact sensors without a
 * calibration). */
static int params_check(const api_param *row, api_pctx *c, api_path *p, api_error *err)
{
	const json_t *u = json_object_get(json_object_get(json_object_get(c->canon, "channels"), "units"), "sensors");
	int contact = is_contact(c), calibrated = json_is_object(json_object_get(c->canon, "calibration"));
	if (!u || (contact && !calibrated))
		return 0;
	api_error_set(err, 422, "invalid_value", "params.channels.units.sensors",
		      "params.channels.units.sensors: the sensor columns are %s, they take no unit",
		      contact ? "raw outputs read through the calibration" : "not used by the accelerometer method");
	return -1;
}

static const api_param_ext needed_ext = {.check = needed_check}, cal_table_ext = {.check = calibration_table_check},
			   cal_ext = {.check = calibration_check}, params_ext = {.check = params_check};

static const api_param output_item[] = {
    NOBOUND("output", API_P_NUMBER, API_DIM_NONE, 0, "a sensor output"), API_PARAM_END};
static const api_param distance_item[] = {
    NOBOUND("distance", API_P_QUANTITY, API_DIM_LENGTH, 0, "the gauge-wall distance it means"), API_PARAM_END};
#define CAL_COLUMN(key, item, doc)                                                                           \
	{key, API_P_LIST, API_DIM_NONE, API_P_REQUIRED | API_P_MISSING_INVALID | API_P_SHAPE_AT_OBJECT, 2,     \
	 ENG_WHIRLID_MAX_CALIBRATION, 0, NULL, item, API_P_NOWHERE, doc}
static const api_param calibration_rows[] = {
    CAL_COLUMN("output", output_item, "sensor outputs"),
    CAL_COLUMN("distance", distance_item, "gauge-wall distances"), API_PARAM_END_CHECK(cal_table_ext)};
#undef CAL_COLUMN

#define IW_Q(key, dim, flags, hi, def, ext, doc)                                                             \
	{key, API_P_QUANTITY, dim, API_P_LO_OPEN | (flags), 0, hi, def, ext, NULL, API_P_NOWHERE, doc}
#define NEEDED (API_P_NULL_DEFAULT | API_P_EXT)
const api_param api_identify_whirl_params[] = {
    {"upload", API_P_STRING, API_DIM_NONE, API_P_REQUIRED | API_P_EXT, 0, API_MAX_UPLOAD_ID_CHARS, 0,
     API_P_MORE(upload_ext), NULL, API_P_NOWHERE, "id of an uploaded CSV or LAS log"},
    {"method", API_P_ENUM, API_DIM_NONE, API_P_REQUIRED, 0, API_MAX_STRING_CHARS, 0, METHODS, NULL,
     API_P_NOWHERE, "accelerometers (sec. 7.3) or contact_sensors (sec. 7.4)"},
    {"channels", API_P_OBJECT, API_DIM_NONE, API_P_REQUIRED, 0, 0, 0, NULL, channel_rows, API_P_NOWHERE,
     "the log's columns by role"},
    IW_Q("accelerometer_radius", API_DIM_LENGTH, NEEDED, INFINITY, 0, API_P_MORE(needed_ext),
	 "R1 of eq. 7.8 (accelerometers)"),
    IW_Q("lowpass", API_DIM_FREQUENCY, API_P_NULL_ABSENT, API_MAX_LOWPASS_HZ, 50, NULL,
	 "cutoff of the zero-phase Butterworth low-pass before eq. 7.9-7.14 (sec. 7.3.5)"),
    IW_Q("bit_radius", API_DIM_LENGTH, NEEDED, INFINITY, 0, API_P_MORE(needed_ext), "R_b (contact sensors)"),
    IW_Q("rotation_speed", API_DIM_FREQUENCY, NEEDED, INFINITY, 0, API_P_MORE(needed_ext),
	 "bit rotation speed (contact sensors); absent: from ax1, ax2 by eq. 7.9"),
    IW_Q("window", API_DIM_TIME, API_P_NULL_DEFAULT, INFINITY, 0, NULL,
	 "length of the windows along the log (default: an eighth of it)"),
    IW_Q("min_whirl_radius", API_DIM_LENGTH, API_P_NULL_ABSENT, INFINITY, 1e-4, NULL, "below it: none"),
    IW_Q("spectrum_resolution", API_DIM_FREQUENCY, API_P_NULL_ABSENT, INFINITY, 0.1, NULL,
	 "frequency resolution of the spectra"),
    {"sync_tolerance", API_P_NUMBER, API_DIM_NONE, API_P_NULL_ABSENT | API_P_LO_OPEN | API_P_HI_INVALID, 0, 0.5,
     0.05, NULL, NULL, API_P_NOWHERE, "|omega - Omega| <= tol omega is synchronous"},
    {"min_coherence", API_P_NUMBER, API_DIM_NONE, API_P_NULL_ABSENT | API_P_LO_OPEN | API_P_HI_INVALID, 0, 1,
     0.5, NULL, NULL, API_P_NOWHERE, "least coherence of a whirl peak"},
    {"filter_order", API_P_INT, API_DIM_NONE, 0, 1, ENG_BUTTER_MAX_ORDER, 4, NULL, NULL, API_P_NOWHERE,
     "order of the Butterworth low-pass"},
    {"trace_points", API_P_INT, API_DIM_NONE, 0, 2, API_MAX_WHIRLID_TRACE_POINTS, 2000, NULL, NULL,
     API_P_NOWHERE, "samples of the traces in the result"},
    {"calibration", API_P_OBJECT, API_DIM_NONE, API_P_NULL_DEFAULT | API_P_EXT, 0, 0, 0, API_P_MORE(cal_ext),
     calibration_rows, API_P_NOWHERE,
     "sensor output to gauge-wall distance, strictly monotonic (Fig. 7.1), interpolated monotone "
     "piecewise-cubic; absent: the columns are distances"},
    API_PARAM_END_CHECK(params_ext)};
#undef IW_Q
#undef NEEDED
#undef NOBOUND

/* The canonical form keeps every default, the channel units as written. */
int api_identify_whirl_normalise(const api_kind *k, const api_model *model, const json_t *params,
				 json_t **canon, api_error *err)
{
	api_path p;
	*canon = NULL;
	api_path_init(&p, "params");
	if (!params) {
		api_error_set(err, 422, "missing_field", "params.upload",
			      "params.upload, params.method and params.channels are required");
		return -1;
	}
	return api_params_read_model(k->params, model, params, &p, canon, NULL, err);
}

/* Reading and identification cost about 1 us per sample and channel (bench_whirlid: 10^6
 * samples of 9 channels in under a second); the log's length is not known before the run,
 * so the estimate takes the reader's row cap at a typical 4 channels, then scales down:
 * the admission check only needs to know the job is bounded. */
double api_identify_whirl_cost(const api_kind *k, const api_model *model, const json_t *canon)
{
	const json_t *ch = json_object_get(canon, "channels");
	double cols = 1 + (json_object_get(ch, "ax1") ? 3 : 0) +
		      (double)json_array_size(json_object_get(ch, "sensors"));
	(void)k;
	(void)model;
	/* bench/bench_cost.c (synthetic logs of 50k and 200k rows, scaled): 0.35 us per value */
	return 0.35e-6 * cols * (double)API_LOG_MAX_ROWS / 4.0;
}

/* ---- the result ------------------------------------------------------------------------ */

static json_t *num(double x)
{
	return isfinite(x) ? json_real(x) : json_null();
}

static json_t *window_json(const eng_whirlid_window *w, int contact)
{
	json_t *o = json_pack("{s:o,s:o,s:o,s:o,s:o,s:o,s:o,s:s}", "t_start_s", num(w->t_start), "t_end_s",
			      num(w->t_end), "rotation_speed_hz", num(w->rotation_speed_hz),
			      "frequency_difference_hz", num(w->frequency_difference_hz), "whirl_speed_hz",
			      num(w->whirl_speed_hz), "whirl_radius_m", num(w->whirl_radius_m), "coherence",
			      num(w->coherence), "regime", eng_whirl_regime_name(w->regime));
	if (o && contact && json_object_set_new(o, "hole_radius_m", num(w->hole_radius_m))) {
		json_decref(o);
		o = NULL;
	}
	/* the synchronous reading's radius includes the accelerometer offsets (eq. 7.17) */
	if (o && !contact &&
	    json_object_set_new(o, "radius_includes_offsets", json_boolean(w->radius_includes_offsets))) {
		json_decref(o);
		o = NULL;
	}
	return o;
}

/* What the dashboard draws (docs/API-results.md 4): the bit-frame vector (accelerometers)
 * or hole-frame centre (contact sensors) as an orbit, the averaged period's pseudo-trajectory,
 * the two-sided spectrum of the complex trace x + i y (negative frequencies: backward) and
 * the warnings. 0, or -1 on memory failure. */
static int drawables_json(const eng_whirlid_result *r, int contact, json_t *res)
{
	json_t *bf = NULL, *orbit = NULL, *sp = NULL, *warnings = json_array();
	int bad = !warnings;
	if (!contact) {
		bf = json_pack("{s:o,s:o,s:o,s:s}", "time_s", api_json_doubles(r->trace_t, r->ntrace, 1.0), "x_m_s2",
			       api_json_doubles(r->trace_x, r->ntrace, 1.0), "y_m_s2",
			       api_json_doubles(r->trace_y, r->ntrace, 1.0), "of",
			       "bit-centre acceleration in the bit frame (offsets removed), m/s2");
		bad |= !bf || json_object_set_new(res, "bit_frame", bf) != 0;
		if (r->nperiod_bins > 0)
			orbit = json_pack("{s:o,s:o,s:s}", "x_m", api_json_doubles(r->pseudo_x, (size_t)r->nperiod_bins, 1.0),
					  "y_m", api_json_doubles(r->pseudo_y, (size_t)r->nperiod_bins, 1.0), "of",
					  "pseudo-trajectory of the bit centre over the averaged period (eq. 7.19-7.20)");
		else
			bad |= warnings && json_array_append_new(
					       warnings, json_pack("{s:s,s:s}", "code", "no_orbit", "message",
								   "no period was averaged (no whirl, or synchronous "
								   "whirl): the bit-frame vector is drawn instead")) != 0;
		bad |= json_object_set_new(res, "orbit", orbit ? orbit : json_null()) != 0;
	}
	if (r->ntrace > 1 && (sp = api_orbit_spectrum_json(r->trace_t, r->trace_x, r->trace_y, (int)r->ntrace,
							    r->trace_t[0]))) {
		json_t *psd = json_incref(json_object_get(sp, "psd_m2_hz"));
		bad |= json_object_del(sp, "psd_m2_hz") != 0 || json_object_set_new(sp, "psd", psd) != 0;
		bad |= json_object_set_new(sp, "of",
					   json_string(contact ? "hole centre x + i y (hole frame), m^2/Hz (Welch, "
								 "Hann): forward > 0, backward < 0"
							       : "bit-frame acceleration a_x + i a_y, (m/s2)^2/Hz "
								 "(Welch, Hann): forward > 0, backward < 0 in the "
								 "bit frame")) != 0;
	}
	bad |= json_object_set_new(res, "spectrum_two_sided", sp ? sp : json_null()) != 0;
	bad |= json_object_set_new(res, "warnings", warnings) != 0;
	return bad ? -1 : 0;
}

static json_t *result_json(const eng_whirlid_result *r, int contact, double bit_radius, size_t samples)
{
	const eng_whirlid_window *w = &r->whole;
	json_t *res = window_json(w, contact), *wins = json_array();
	if (!res || !wins)
		goto fail;
	for (int i = 0; i < r->nwindows; i++)
		if (json_array_append_new(wins, window_json(&r->windows[i], contact)))
			goto fail;
	if (json_object_set_new(res, "windows", wins))
		goto fail;
	wins = NULL;
	json_t *spec = json_pack("{s:s,s:o,s:o,s:o,s:o,s:o}", "of",
				 contact ? "contact sensor distances (mean of the sensors' "
					   "autospectra), m^2/Hz"
					 : "bit-centre acceleration a_xb, (m/s^2)^2/Hz",
				 "frequency_hz", api_json_doubles(r->spectrum_hz, r->nspectrum, 1.0), "psd",
				 api_json_doubles(r->spectrum_psd, r->nspectrum, 1.0),
				 contact ? "hitting_frequency_hz" : "peak_hz", num(r->spectrum_peak_hz),
				 "frequency_difference_hz", num(r->spectrum_frequency_difference_hz),
				 "whirl_speed_hz", num(r->spectrum_whirl_speed_hz));
	json_t *trace =
	    json_pack("{s:o,s:o,s:o,s:o}", "time_s", api_json_doubles(r->trace_t, r->ntrace, 1.0),
		      "phase_rad", api_json_doubles(r->trace_phase, r->ntrace, 1.0),
		      contact ? "x_m" : "a_xb_m_s2", api_json_doubles(r->trace_x, r->ntrace, 1.0),
		      contact ? "y_m" : "a_yb_m_s2", api_json_doubles(r->trace_y, r->ntrace, 1.0));
	if (!spec || !trace || json_object_set_new(res, "spectrum", spec) ||
	    json_object_set_new(res, contact ? "hole_centre" : "bit_acceleration", trace))
		goto fail;
	if (r->ntrace && !isnan(r->trace_rotation_hz[0])) {
		if (json_object_set_new(trace, "rotation_speed_hz",
					api_json_doubles(r->trace_rotation_hz, r->ntrace, 1.0)))
			goto fail;
	}
	if (contact && json_object_set_new(trace, "hole_radius_m",
					   api_json_doubles(r->trace_hole_radius, r->ntrace, 1.0)))
		goto fail;
	json_t *avg = json_null();
	if (r->nperiod_bins > 0) {
		avg = json_pack(
		    "{s:f,s:i,s:o,s:o}", "period_s", r->period_s, "periods", r->periods_averaged,
		    contact ? "x_m" : "a_xb_m_s2", api_json_doubles(r->avg_x, (size_t)r->nperiod_bins, 1.0),
		    contact ? "y_m" : "a_yb_m_s2", api_json_doubles(r->avg_y, (size_t)r->nperiod_bins, 1.0));
		if (avg && !contact &&
		    json_object_set_new(
			avg, "pseudo_trajectory",
			json_pack("{s:o,s:o}", "x_m",
				  api_json_doubles(r->pseudo_x, (size_t)r->nperiod_bins, 1.0), "y_m",
				  api_json_doubles(r->pseudo_y, (size_t)r->nperiod_bins, 1.0)))) {
			json_decref(avg);
			avg = NULL;
		}
	}
	if (!avg || json_object_set_new(res, "time_average", avg))
		goto fail;
	if (drawables_json(r, contact, res) != 0)
		goto fail;
	json_t *extra = json_pack("{s:s,s:I,s:f}", "method", contact ? "contact_sensors" : "accelerometers",
				  "samples", (json_int_t)samples, "sample_hz", r->sample_hz);
	if (!extra || json_object_update(res, extra)) {
		json_decref(extra);
		goto fail;
	}
	json_decref(extra);
	if (!contact && (json_object_set_new(res, "shocks_detected", json_integer((json_int_t)r->shocks_detected)) ||
			 json_object_set_new(res, "samples_excluded", json_integer((json_int_t)r->samples_excluded))))
		goto fail;
	if (contact) {
		/* Rolling on the wall: the whirl radius reaches the clearance R_h - R_b (sec. 5.2.2);
		 * 5 % of the clearance allows for the fit's noise. */
		double clear = w->hole_radius_m - bit_radius;
		int touch = w->regime != ENG_WHIRL_NONE && clear > 0 && w->whirl_radius_m >= 0.95 * clear;
		if (json_object_set_new(res, "contact", json_boolean(touch)) ||
		    json_object_set_new(res, "calibration_clamped",
					json_integer((json_int_t)r->calibration_clamped)))
			goto fail;
	}
	return res;
fail:
	json_decref(wins);
	json_decref(res);
	return NULL;
}

/* The columns a job reads: time, [ax1 ax2 ay], [sensors...], each with the request field that
 * named it (for errors) and the factor of its unit to SI. pathbuf holds the sensors' paths.
 * Returns the count, or -1 with err (an unknown unit: normalise checked them, so only a
 * canonical request from elsewhere gets here). */
typedef struct {
	const char *names[API_LOG_MAX_READ_COLUMNS], *paths[API_LOG_MAX_READ_COLUMNS];
	double scale[API_LOG_MAX_READ_COLUMNS];
	double angle[ENG_WHIRLID_MAX_SENSORS];
	char pathbuf[ENG_WHIRLID_MAX_SENSORS][48];
	int ncols, nsensors, has_acc, contact;
	char file[1024];
} job_columns;

static int job_columns_of(const json_t *canon, const char *uploads_dir, job_columns *jc, api_error *err)
{
	const json_t *ch = json_object_get(canon, "channels");
	const json_t *units = json_object_get(ch, "units");
	const json_t *sensors = json_object_get(ch, "sensors");
	const char *roles[API_LOG_MAX_READ_COLUMNS];
	int n = 0;
	jc->contact = strcmp(json_string_value(json_object_get(canon, "method")), "contact_sensors") == 0;
	jc->has_acc = json_object_get(ch, "ax1") != NULL;
	jc->nsensors = (int)json_array_size(sensors);
	if (api_upload_file(uploads_dir, json_string_value(json_object_get(canon, "upload")), jc->file,
			    sizeof jc->file, err) != 0)
		return -1;
	roles[n] = "time";
	jc->paths[n] = "params.channels.time";
	jc->names[n++] = json_string_value(json_object_get(ch, "time"));
	if (jc->has_acc)
		for (int i = 0; i < 3; i++) {
			static const char *const ap[3] = {"params.channels.ax1", "params.channels.ax2",
							  "params.channels.ay"};
			roles[n] = accel_roles[i];
			jc->paths[n] = ap[i];
			jc->names[n++] = json_string_value(json_object_get(ch, accel_roles[i]));
		}
	for (int i = 0; i < jc->nsensors; i++) {
		const json_t *sv = json_array_get(sensors, (size_t)i);
		snprintf(jc->pathbuf[i], sizeof jc->pathbuf[i], "params.channels.sensors[%d].column", i);
		roles[n] = "sensors";
		jc->paths[n] = jc->pathbuf[i];
		jc->names[n++] = json_string_value(json_object_get(sv, "column"));
		jc->angle[i] = json_number_value(json_object_get(sv, "angle"));
	}
	for (int i = 0; i < n; i++) {
		const json_t *u = json_object_get(units, roles[i]);
		api_dim dim = i == 0				 ? API_DIM_TIME
			      : strcmp(roles[i], "sensors") == 0 ? API_DIM_LENGTH
								 : API_DIM_ACCELERATION;
		api_dim found;
		jc->scale[i] = 1.0;
		if (u && api_unit_lookup(json_string_value(u), dim, &jc->scale[i], &found) != 0) {
			api_error_set(err, 422, "unknown_unit", "params.channels.units",
				      "params.channels.units.%s: unknown unit", roles[i]);
			return -1;
		}
	}
	jc->ncols = n;
	return n;
}

static int no_upload(api_error *err, const json_t *canon)
{
	api_upload_missing(err, json_string_value(json_object_get(canon, "upload")));
	return -1;
}

/* What the log decides and a request can be told before it is queued: the upload exists, the
 * named columns are in it, and it is long enough for the method (ENG_WHIRLID_MIN_SAMPLES,
 * and more than twice the padding of the low-pass, eng_butter_padding, when the
 * accelerometers are read). Reads the header and at most API_LOG_MAX_HEAD_ROWS rows (a longer
 * low-pass need is left to the run). 0, or -1 with a 422 naming the field. */
int api_identify_whirl_check_upload(const api_kind *k, const json_t *canon, const char *uploads_dir,
				    api_error *err)
{
	job_columns jc;
	double *data[API_LOG_MAX_READ_COLUMNS] = {0};
	size_t nrows = 0;
	if (!uploads_dir) {
		api_error_set(err, 500, "engine_error", "", "%s: no uploads directory", k->name);
		return -1;
	}
	if (job_columns_of(canon, uploads_dir, &jc, err) < 0)
		return -1;
	/* The header and two rows: every named column, and the sample step. */
	if (api_log_read_head(jc.file, jc.ncols, jc.names, jc.paths, 2, data, &nrows, err) != 0) {
		if (err->http_status == 500 && strcmp(err->code, "io_error") == 0)
			return no_upload(err, canon);
		return -1;
	}
	double dt = nrows == 2 ? (data[0][1] - data[0][0]) * jc.scale[0] : 0;
	for (int i = 0; i < jc.ncols; i++)
		free(data[i]);
	size_t need = ENG_WHIRLID_MIN_SAMPLES;
	const char *why = "";
	char whybuf[160];
	if (jc.has_acc && dt > 0 && isfinite(dt)) {
		eng_butter f;
		double lp = json_number_value(json_object_get(canon, "lowpass"));
		int order = (int)json_integer_value(json_object_get(canon, "filter_order"));
		if (eng_butter_design(order, lp, 1.0 / dt, &f) != ENG_OK) {
			api_error_set(err, 422, "invalid_value", "params.lowpass",
				      "params.lowpass (%g Hz) must be below half the log's sample rate "
				      "(%g Hz)",
				      lp, 0.5 / dt);
			return -1;
		}
		size_t pad = eng_butter_padding(&f);
		if (2 * pad + 1 > need) {
			need = 2 * pad + 1;
			snprintf(whybuf, sizeof whybuf, " for a %g Hz low-pass (more than %zu samples, %g s)",
				 lp, 2 * pad, 2 * (double)pad * dt);
			why = whybuf;
		}
	}
	if (need > API_LOG_MAX_HEAD_ROWS)
		return 0; /* the run decides */
	if (nrows == 2) {
		if (api_log_read_head(jc.file, 1, jc.names, jc.paths, need, data, &nrows, err) != 0)
			return -1;
		free(data[0]);
	}
	if (nrows < need) {
		api_error_set(err, 422, "invalid_value", "params.upload",
			      "params.upload: the log has %zu samples, too short%s; at least %zu are "
			      "needed",
			      nrows, why, need);
		return -1;
	}
	return 0;
}

int api_identify_whirl_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
			   api_error *err)
{
	const char *uploads_dir = ctx->uploads_dir;
	const eng_control *ctl = ctx->ctl;
	job_columns jc;
	const char *const *names = jc.names;
	const char *const *paths = jc.paths;
	double *const scale = jc.scale;
	double *const ang = jc.angle;
	double *data[API_LOG_MAX_READ_COLUMNS] = {0};
	double *co = NULL, *cd = NULL;
	eng_whirlid_result *r = NULL;
	char why[ENG_WHIRLID_REASON];
	size_t nrows = 0;
	int rc = -1, ncols = 0;
	*result = NULL;
	if (!uploads_dir) {
		api_error_set(err, 500, "engine_error", "", "%s: no uploads directory", k->name);
		return -1;
	}
	if ((ncols = job_columns_of(canon, uploads_dir, &jc, err)) < 0)
		return -1;
	const int contact = jc.contact, has_acc = jc.has_acc, ns = jc.nsensors;
	const char *const file = jc.file;
	if (api_upload_read_columns(file, ncols, names, paths, 0, 0, data, &nrows, NULL, err) != 0) {
		if (err->http_status == 500 && strcmp(err->code, "io_error") == 0)
			no_upload(err, canon);
		return -1;
	}
	for (int i = 0; i < ncols; i++)
		if (scale[i] != 1.0)
			for (size_t j = 0; j < nrows; j++)
				data[i][j] *= scale[i];

	eng_whirlid_options o = {0};
	const json_t *wv = json_object_get(canon, "window");
	o.window_s = json_is_number(wv) ? json_number_value(wv) : 0;
	o.min_whirl_radius_m = json_number_value(json_object_get(canon, "min_whirl_radius"));
	o.sync_tolerance = json_number_value(json_object_get(canon, "sync_tolerance"));
	o.min_coherence = json_number_value(json_object_get(canon, "min_coherence"));
	o.spectrum_resolution_hz = json_number_value(json_object_get(canon, "spectrum_resolution"));
	o.filter_order = (int)json_integer_value(json_object_get(canon, "filter_order"));
	o.trace_points = (int)json_integer_value(json_object_get(canon, "trace_points"));
	eng_whirlid_accel a = {.n = nrows, .time = data[0]};
	if (has_acc) {
		a.ax1 = data[1];
		a.ax2 = data[2];
		a.ay = data[3];
		a.accelerometer_radius = json_number_value(json_object_get(canon, "accelerometer_radius"));
		a.lowpass_hz = json_number_value(json_object_get(canon, "lowpass"));
	}
	int st;
	double Rb = 0;
	if (contact) {
		const json_t *cal = json_object_get(canon, "calibration");
		size_t m = json_array_size(json_object_get(cal, "output"));
		if (m) {
			co = malloc(m * sizeof(double));
			cd = malloc(m * sizeof(double));
			if (!co || !cd) {
				oom(err, k->name);
				goto out;
			}
			for (size_t i = 0; i < m; i++) {
				co[i] = json_number_value(json_array_get(json_object_get(cal, "output"), i));
				cd[i] =
				    json_number_value(json_array_get(json_object_get(cal, "distance"), i));
			}
		}
		const json_t *rv = json_object_get(canon, "rotation_speed");
		Rb = json_number_value(json_object_get(canon, "bit_radius"));
		eng_whirlid_contact c = {.n = nrows,
					 .time = data[0],
					 .nsensors = ns,
					 .sensor = (const double *const *)(data + (has_acc ? 4 : 1)),
					 .angle = ang,
					 .bit_radius = Rb,
					 .ncalibration = (int)m,
					 .cal_output = co,
					 .cal_distance = cd,
					 .rotation_speed_hz = json_is_number(rv) ? json_number_value(rv) : 0,
					 .accel = has_acc ? &a : NULL};
		st = eng_whirlid_contact_sensors(&c, &o, ctl, &r, why, sizeof why);
	} else {
		st = eng_whirlid_accelerometers(&a, &o, ctl, &r, why, sizeof why);
	}
	if (st == ENG_EINVAL) {
		/* What only shows at run time (a log too short for the filter, a calibration that
		 * turns back, ...): the engine's reason, for the user. */
		api_error_set(err, 422, "invalid_value", "params", "%s: %s", k->name, why);
		goto out;
	}
	if (st != ENG_OK) {
		api_error_engine(err, st, k->name);
		goto out;
	}
	if (!(*result = result_json(r, contact, Rb, nrows))) {
		oom(err, k->name);
		goto out;
	}
	rc = 0;
out:
	for (int i = 0; i < ncols; i++)
		free(data[i]);
	free(co);
	free(cd);
	eng_whirlid_result_free(r);
	return rc;
}

/* The windows along the log as a table. */
int api_identify_whirl_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err)
{
	const json_t *wins = json_object_get(result, "windows");
	size_t i;
	json_t *w;
	if (!json_is_array(wins)) {
		api_error_set(err, 422, "invalid_value", "windows", "the result has no windows array");
		return -1;
	}
	int contact = json_object_get(result, "hole_radius_m") != NULL;
	api_buf_printf(b,
		       "t_start_s,t_end_s,rotation_speed_hz,frequency_difference_hz,"
		       "whirl_speed_hz,whirl_radius_m,%scoherence,regime\n",
		       contact ? "hole_radius_m," : "");
	json_array_foreach(wins, i, w)
	{
		static const char *const f[6] = {"t_start_s",	      "t_end_s",
						 "rotation_speed_hz", "frequency_difference_hz",
						 "whirl_speed_hz",    "whirl_radius_m"};
		for (int j = 0; j < 6; j++)
			api_buf_printf(b, "%.12g,", json_number_value(json_object_get(w, f[j])));
		if (contact)
			api_buf_printf(b, "%.12g,", json_number_value(json_object_get(w, "hole_radius_m")));
		api_buf_printf(b, "%.6g,%s\n", json_number_value(json_object_get(w, "coherence")),
			       json_string_value(json_object_get(w, "regime")));
	}
	if (b->failed) {
		api_error_set(err, 500, "engine_error", "", "%s: the table is too large", k->name);
		return -1;
	}
	return 0;
}
