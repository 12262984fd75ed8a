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

#define Q  "[\"number\",\"string\"]"
#define QN "[\"number\",\"string\",\"null\"]"
const char api_identify_whirl_schema[] =
    "{\"$schema\":\"https://json-schema.org/draft/2020-12/schema\",\"type\":\"object\","
    "\"additionalProperties\":false,\"required\":[\"upload\",\"method\",\"channels\"],"
    "\"properties\":{"
    "\"upload\":{\"type\":\"string\",\"description\":\"id of an uploaded CSV or LAS log\"},"
    "\"method\":{\"enum\":[\"accelerometers\",\"contact_sensors\"]},"
    "\"channels\":{\"type\":\"object\",\"additionalProperties\":false,\"required\":[\"time\"],"
    "\"properties\":{\"time\":{\"type\":\"string\"},"
    "\"ax1\":{\"type\":\"string\",\"description\":\"radial accelerometer at theta = 0, radius "
    "accelerometer_radius (eq. 7.8)\"},"
    "\"ax2\":{\"type\":\"string\",\"description\":\"the opposite one, theta = 180 deg\"},"
    "\"ay\":{\"type\":\"string\",\"description\":\"Y_b accelerometer at the bit axis (eq. 7.10b)\"},"
    "\"sensors\":{\"type\":\"array\",\"minItems\":3,\"maxItems\":64,\"items\":{\"type\":\"object\","
    "\"additionalProperties\":false,\"required\":[\"column\",\"angle\"],\"properties\":{"
    "\"column\":{\"type\":\"string\"},\"angle\":{\"type\":" Q ",\"description\":\"alpha in the "
    "bit frame (rad, deg)\"}}},\"description\":\"contact sensors (eq. 7.23)\"},"
    "\"units\":{\"type\":\"object\",\"additionalProperties\":{\"type\":\"string\"},\"description\":"
    "\"unit per role (time, ax1, ax2, ay, sensors) when the log is not in SI: \\\"ms\\\", "
    "\\\"g\\\", \\\"mm\\\"\"}}},"
    "\"accelerometer_radius\":{\"type\":" QN ",\"description\":\"R1 of eq. 7.8 (accelerometers)\"},"
    "\"lowpass\":{\"type\":" QN ",\"default\":\"50 Hz\",\"description\":\"cutoff of the zero-phase "
    "Butterworth low-pass before eq. 7.9-7.14 (sec. 7.3.5)\"},"
    "\"filter_order\":{\"type\":\"integer\",\"minimum\":1,\"maximum\":12,\"default\":4},"
    "\"bit_radius\":{\"type\":" QN ",\"description\":\"R_b (contact sensors)\"},"
    "\"calibration\":{\"type\":[\"object\",\"null\"],\"additionalProperties\":false,"
    "\"required\":[\"output\",\"distance\"],\"properties\":{\"output\":{\"type\":\"array\","
    "\"items\":{\"type\":\"number\"}},\"distance\":{\"type\":\"array\",\"items\":{\"type\":" Q "}}},"
    "\"description\":\"sensor output to gauge-wall distance, strictly monotonic (Fig. 7.1), "
    "interpolated monotone piecewise-cubic; absent: the columns are distances\"},"
    "\"rotation_speed\":{\"type\":" QN ",\"description\":\"bit rotation speed (contact sensors); "
    "absent: from ax1, ax2 by eq. 7.9\"},"
    "\"window\":{\"type\":" QN ",\"description\":\"length of the windows along the log (default: "
    "an eighth of it)\"},"
    "\"sync_tolerance\":{\"type\":\"number\",\"exclusiveMinimum\":0,\"maximum\":0.5,"
    "\"default\":0.05,\"description\":\"|omega - Omega| <= tol omega is synchronous\"},"
    "\"min_whirl_radius\":{\"type\":" Q ",\"default\":\"0.1 mm\",\"description\":\"below it: none\"},"
    "\"min_coherence\":{\"type\":\"number\",\"exclusiveMinimum\":0,\"maximum\":1,\"default\":0.5},"
    "\"spectrum_resolution\":{\"type\":" Q ",\"default\":\"0.1 Hz\"},"
    "\"trace_points\":{\"type\":\"integer\",\"minimum\":2,\"maximum\":20000,\"default\":2000}}}";

const char api_identify_whirl_example[] =
    "{\"kind\":\"identify.whirl\",\"params\":{\"upload\":\"0123abcd\",\"method\":\"accelerometers\","
    "\"channels\":{\"time\":\"time\",\"ax1\":\"ax1\",\"ax2\":\"ax2\",\"ay\":\"ay\","
    "\"units\":{\"ax1\":\"g\",\"ax2\":\"g\",\"ay\":\"g\"}},"
    "\"accelerometer_radius\":\"100 mm\",\"lowpass\":\"50 Hz\",\"window\":\"2 s\"}}";

static const char *const accel_roles[3] = {"ax1", "ax2", "ay"};

static int oom(api_error *err, const char *what)
{
	api_error_set(err, 500, "engine_error", "", "%s: out of memory", what);
	return -1;
}

/* The numbers of params (absent or null: the default). */
enum { IW_R1, IW_LOWPASS, IW_RB, IW_ROT, IW_WINDOW, IW_MINR, IW_RES, IW_TOL, IW_COH, IW_NNUM };
#define IW_Q(key, dim, def)                                                                                  \
	{                                                                                                    \
		key, API_P_QUANTITY, dim, API_P_NULL_ABSENT | API_P_LO_OPEN, 0, INFINITY, def, NULL, NULL,   \
		    API_P_NOWHERE, NULL                                                                      \
	}
static const api_param iw_numbers[IW_NNUM] = {
    [IW_R1] = IW_Q("accelerometer_radius", API_DIM_LENGTH, 0),
    [IW_LOWPASS] = {"lowpass", API_P_QUANTITY, API_DIM_FREQUENCY, API_P_NULL_ABSENT | API_P_LO_OPEN, 0,
		    API_MAX_LOWPASS_HZ, 50, NULL, NULL, API_P_NOWHERE, NULL},
    [IW_RB] = IW_Q("bit_radius", API_DIM_LENGTH, 0),
    [IW_ROT] = IW_Q("rotation_speed", API_DIM_FREQUENCY, 0),
    [IW_WINDOW] = IW_Q("window", API_DIM_TIME, 0),
    [IW_MINR] = IW_Q("min_whirl_radius", API_DIM_LENGTH, 1e-4),
    [IW_RES] = IW_Q("spectrum_resolution", API_DIM_FREQUENCY, 0.1),
    [IW_TOL] = {"sync_tolerance", API_P_NUMBER, API_DIM_NONE,
		API_P_NULL_ABSENT | API_P_LO_OPEN | API_P_HI_INVALID, 0, 0.5, 0.05, NULL, NULL, API_P_NOWHERE,
		NULL},
    [IW_COH] = {"min_coherence", API_P_NUMBER, API_DIM_NONE,
		API_P_NULL_ABSENT | API_P_LO_OPEN | API_P_HI_INVALID, 0, 1, 0.5, NULL, NULL, API_P_NOWHERE,
		NULL},
};
#undef IW_Q

/* A column name (required). */
static int column_name(const json_t *obj, const char *key, api_path *p, const char **out, api_error *err)
{
	if (api_get_string(obj, key, NULL, API_MAX_COLUMN_NAME_CHARS, p, out, err) != 0)
		return -1;
	if (!**out) {
		size_t old = api_path_key(p, key);
		api_error_set(err, 422, "invalid_value", p->s, "%s must name a column of the log", p->s);
		api_path_pop(p, old);
		return -1;
	}
	return 0;
}

/* The per-role units: {"role": "unit"} with role in roles, each unit of dimension dim[role]. */
static int check_units(const json_t *units, int contact, int calibrated, api_path *p, json_t **out,
		       api_error *err)
{
	static const char *const keys[] = {"time", "ax1", "ax2", "ay", "sensors", NULL};
	const char *key;
	json_t *val;
	*out = json_object();
	if (!*out)
		return oom(err, "identify.whirl");
	if (!units || json_is_null(units))
		return 0;
	size_t old = api_path_key(p, "units");
	int rc = api_check_object(units, keys, p, err);
	json_object_foreach((json_t *)units, key, val)
	{
		if (rc != 0)
			break;
		size_t o2 = api_path_key(p, key);
		api_dim dim = strcmp(key, "time") == 0	    ? API_DIM_TIME
			      : strcmp(key, "sensors") == 0 ? API_DIM_LENGTH
							    : API_DIM_ACCELERATION;
		double f;
		api_dim found;
		if (!json_is_string(val) || json_string_length(val) > API_MAX_STRING_CHARS) {
			api_error_set(err, 422, "invalid_value", p->s, "%s must be a unit string", p->s);
			rc = -1;
		} else if (strcmp(key, "sensors") == 0 && (!contact || calibrated)) {
			api_error_set(err, 422, "invalid_value", p->s,
				      "%s: the sensor columns are %s, they take no unit", p->s,
				      contact ? "raw outputs read through the calibration"
					      : "not used by the accelerometer method");
			rc = -1;
		} else {
			int lk = api_unit_lookup(json_string_value(val), dim, &f, &found);
			if (lk != 0) {
				api_error_set(err, 422, lk < 0 ? "unknown_unit" : "wrong_dimension", p->s,
					      "%s: \"%s\" is not a unit of %s (%s)", p->s,
					      json_string_value(val), api_dim_name(dim), api_dim_units(dim));
				rc = -1;
			} else if (json_object_set(*out, key, val) != 0) {
				rc = oom(err, "identify.whirl");
			}
		}
		api_path_pop(p, o2);
	}
	api_path_pop(p, old);
	return rc;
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

/* channels.sensors of contact_sensors: 3 to ENG_WHIRLID_MAX_SENSORS {"column", "angle"} at
 * distinct angles, into ch. */
static int iw_sensors(const json_t *sv, api_path *p, json_t *ch, api_error *err)
{
	static const char *const s_keys[] = {"column", "angle", NULL};
	const char *name;
	size_t o2 = api_path_key(p, "sensors");
	size_t ns = json_array_size(sv);
	if (!json_is_array(sv) || ns < 3 || ns > ENG_WHIRLID_MAX_SENSORS) {
		api_error_set(err, 422, sv ? "invalid_value" : "missing_field", p->s,
			      "%s must list between 3 and %d contact sensors {\"column\", "
			      "\"angle\"} (three fix the hole circle, eq. 7.24)",
			      p->s, ENG_WHIRLID_MAX_SENSORS);
		return -1;
	}
	json_t *arr = json_array();
	if (!arr || json_object_set_new(ch, "sensors", arr))
		return oom(err, "identify.whirl");
	for (size_t i = 0; i < ns; i++) {
		const json_t *e = json_array_get(sv, i);
		size_t o3 = api_path_index(p, i);
		double ang;
		if (api_check_object(e, s_keys, p, err) || column_name(e, "column", p, &name, err))
			return -1;
		size_t o4 = api_path_key(p, "angle");
		const json_t *av = json_object_get(e, "angle");
		if (!av) {
			api_error_set(err, 422, "missing_field", p->s, "%s is required", p->s);
			return -1;
		}
		if (api_quantity(av, API_DIM_ANGLE, 0, p->s, &ang, err))
			return -1;
		/* Distinct angles modulo 2 pi (as the engine requires, checked here so that
		 * the request is refused before it is queued): two sensors at one angle add
		 * no geometry to the circle of eq. 7.28. */
		for (size_t j = 0; j < i; j++) {
			const json_t *prev = json_object_get(json_array_get(arr, j), "angle");
			if (fabs(remainder(ang - json_number_value(prev), 2 * M_PI)) < 1e-6) {
				api_error_set(err, 422, "invalid_value", p->s,
					      "%s: the sensor is at the angle of sensors[%zu] "
					      "(%.6g deg); the angles must be distinct",
					      p->s, j, ang * 180 / M_PI);
				return -1;
			}
		}
		api_path_pop(p, o4);
		json_t *row = json_pack("{s:s,s:f}", "column", name, "angle", ang);
		if (!row || json_array_append_new(arr, row))
			return oom(err, "identify.whirl");
		api_path_pop(p, o3);
	}
	api_path_pop(p, o2);
	return 0;
}

/* params.channels into ch: the time column, the accelerometers (ax1, ax2, ay: all three or
 * none with contact_sensors), the contact sensors, the per-role units. */
static int iw_channels(const json_t *params, int contact, int calibrated, api_path *p, json_t *ch,
		       api_error *err)
{
	static const char *const ch_keys[] = {"time", "ax1", "ax2", "ay", "sensors", "units", NULL};
	const char *name;
	json_t *units = NULL;
	const json_t *chv = json_object_get(params, "channels");
	size_t old = api_path_key(p, "channels");
	if (!chv) {
		api_error_set(err, 422, "missing_field", p->s, "%s is required", p->s);
		return -1;
	}
	if (api_check_object(chv, ch_keys, p, err) != 0 || column_name(chv, "time", p, &name, err))
		return -1;
	if (json_object_set_new(ch, "time", json_string(name)))
		return oom(err, "identify.whirl");
	int naccel = 0;
	for (int r = 0; r < 3; r++)
		if (json_object_get(chv, accel_roles[r]))
			naccel++;
	if (!contact || naccel) {
		if (naccel != 3) {
			for (int r = 0; r < 3; r++)
				if (!json_object_get(chv, accel_roles[r])) {
					size_t o2 = api_path_key(p, accel_roles[r]);
					api_error_set(err, 422, "missing_field", p->s, "%s is required%s",
						      p->s,
						      contact ? " with the other accelerometer channels"
							      : " by the accelerometer method");
					api_path_pop(p, o2);
					return -1;
				}
		}
		for (int r = 0; r < 3; r++) {
			if (column_name(chv, accel_roles[r], p, &name, err))
				return -1;
			if (json_object_set_new(ch, accel_roles[r], json_string(name)))
				return oom(err, "identify.whirl");
		}
	}
	const json_t *sv = json_object_get(chv, "sensors");
	if (contact) {
		if (iw_sensors(sv, p, ch, err) != 0)
			return -1;
	} else if (sv) {
		size_t o2 = api_path_key(p, "sensors");
		api_error_set(err, 422, "invalid_value", p->s, "%s is for method contact_sensors", p->s);
		api_path_pop(p, o2);
		return -1;
	}
	if (check_units(json_object_get(chv, "units"), contact, calibrated, p, &units, err)) {
		json_decref(units);
		return -1;
	}
	if (json_object_set_new(ch, "units", units))
		return oom(err, "identify.whirl");
	api_path_pop(p, old);
	return 0;
}

/* The numbers of params (iw_numbers, and the integers) into the canonical c; which are
 * required depends on the method and the channels ch. */
static int iw_numbers_read(const json_t *params, int contact, const json_t *ch, api_path *p, json_t *c,
			   api_error *err)
{
	int order, trace;
	double num_v[IW_NNUM];
	int num_has[IW_NNUM];
	for (int i = 0; i < IW_NNUM; i++)
		if (api_param_quantity(params, &iw_numbers[i], p, &num_v[i], &num_has[i], err) != 0)
			return -1;
	double R1 = num_v[IW_R1], lp = num_v[IW_LOWPASS], Rb = num_v[IW_RB], rot = num_v[IW_ROT];
	double win = num_v[IW_WINDOW], minr = num_v[IW_MINR], res = num_v[IW_RES], tol = num_v[IW_TOL];
	double coh = num_v[IW_COH];
	if (!num_has[IW_R1] && json_object_get(ch, "ax1")) {
		api_error_set(err, 422, "missing_field", "params.accelerometer_radius",
			      "params.accelerometer_radius (R1 of eq. 7.8) is required with ax1 and ax2");
		return -1;
	}
	if (contact && !num_has[IW_RB]) {
		api_error_set(err, 422, "missing_field", "params.bit_radius",
			      "params.bit_radius (R_b of eq. 7.23) is required by contact_sensors");
		return -1;
	}
	if (contact && !num_has[IW_ROT] && !json_object_get(ch, "ax1")) {
		api_error_set(err, 422, "missing_field", "params.rotation_speed",
			      "params.rotation_speed is required unless channels ax1, ax2 and ay "
			      "give it (eq. 7.9)");
		return -1;
	}
	if (api_get_int(params, "filter_order", 4, 1, ENG_BUTTER_MAX_ORDER, p, &order, err) ||
	    api_get_int(params, "trace_points", 2000, 2, API_MAX_WHIRLID_TRACE_POINTS, p, &trace, err))
		return -1;
	json_t *o = json_pack(
	    "{s:o,s:f,s:i,s:o,s:o,s:o,s:f,s:f,s:f,s:f,s:i}", "accelerometer_radius",
	    R1 > 0 ? json_real(R1) : json_null(), "lowpass", lp, "filter_order", order, "bit_radius",
	    Rb > 0 ? json_real(Rb) : json_null(), "rotation_speed", rot > 0 ? json_real(rot) : json_null(),
	    "window", win > 0 ? json_real(win) : json_null(), "sync_tolerance", tol, "min_whirl_radius", minr,
	    "min_coherence", coh, "spectrum_resolution", res, "trace_points", trace);
	int bad = !o || json_object_update(c, o) != 0;
	json_decref(o);
	return bad ? oom(err, "identify.whirl") : 0;
}

/* params.calibration of contact_sensors (Fig. 7.1): output[] and distance[], strictly
 * monotonic in both; *cal a new canonical object (freed by the caller, also on error). */
static int iw_calibration(const json_t *calv, int contact, api_path *p, json_t **cal, api_error *err)
{
	size_t o2 = api_path_key(p, "calibration");
	static const char *const cal_keys[] = {"output", "distance", NULL};
	const json_t *ov = json_object_get(calv, "output"), *dv = json_object_get(calv, "distance");
	if (!contact) {
		api_error_set(err, 422, "invalid_value", p->s, "%s is for method contact_sensors", p->s);
		return -1;
	}
	if (api_check_object(calv, cal_keys, p, err))
		return -1;
	size_t m = json_array_size(ov);
	if (!json_is_array(ov) || !json_is_array(dv) || m < 2 || m > ENG_WHIRLID_MAX_CALIBRATION ||
	    json_array_size(dv) != m) {
		api_error_set(err, 422, "invalid_value", p->s,
			      "%s needs output[] and distance[] of the same length, 2 to %d points", p->s,
			      ENG_WHIRLID_MAX_CALIBRATION);
		return -1;
	}
	json_t *oa = json_array(), *da = json_array();
	*cal = json_pack("{s:o,s:o}", "output", oa, "distance", da);
	if (!oa || !da || !*cal)
		return oom(err, "identify.whirl");
	for (size_t i = 0; i < m; i++) {
		double d;
		const json_t *o = json_array_get(ov, i);
		size_t o3 = api_path_key(p, "output");
		api_path_index(p, i);
		if (!json_is_number(o) || !isfinite(json_number_value(o))) {
			api_error_set(err, 422, "invalid_value", p->s, "%s must be a number", p->s);
			return -1;
		}
		api_path_pop(p, o3);
		o3 = api_path_key(p, "distance");
		api_path_index(p, i);
		if (api_quantity(json_array_get(dv, i), API_DIM_LENGTH, 0, p->s, &d, err)) {
			return -1;
		}
		api_path_pop(p, o3);
		if (json_array_append_new(oa, json_real(api_round_sig(json_number_value(o)))) ||
		    json_array_append_new(da, json_real(d))) {
			return oom(err, "identify.whirl");
		}
		/* Strictly monotonic in both columns (Fig. 7.1: an output maps to one distance),
		 * as the engine requires; refused here, before the job is queued. */
		if (i >= 1 && cal_turns(oa, da, i)) {
			o3 = api_path_key(p, cal_turns(oa, da, i) == 1 ? "output" : "distance");
			api_path_index(p, i);
			api_error_set(err, 422, "invalid_value", p->s,
				      "%s: the calibration must be strictly monotonic in output and "
				      "in distance (one output, one distance, Fig. 7.1); it turns "
				      "back or repeats at point %zu",
				      p->s, i);
			return -1;
		}
	}
	api_path_pop(p, o2);
	return 0;
}

/* One piece per part of params (iw_channels, iw_numbers_read, iw_calibration); the
 * canonical form keeps every default, the channel units as written. */
int api_identify_whirl_normalise(const api_kind *k, const api_model *model, const json_t *params,
				 json_t **canon, api_error *err)
{
	static const char *const keys[] = {"upload",	     "method",
					   "channels",	     "accelerometer_radius",
					   "lowpass",	     "filter_order",
					   "bit_radius",     "calibration",
					   "rotation_speed", "window",
					   "sync_tolerance", "min_whirl_radius",
					   "min_coherence",  "spectrum_resolution",
					   "trace_points",   NULL};
	api_path p;
	json_t *c = NULL, *ch = NULL, *cal = NULL;
	const char *upload, *method;
	int rc = -1;
	(void)model;
	*canon = NULL;
	api_path_init(&p, "params");
	if (!params) {
		api_error_set(err, 422, "missing_field", "params.upload",
			      "params.upload, params.method and params.channels are required");
		return -1;
	}
	if (api_check_object(params, keys, &p, err) != 0 ||
	    api_upload_id_read(params, &p, &upload, err) != 0 ||
	    api_get_string(params, "method", NULL, API_MAX_STRING_CHARS, &p, &method, err) != 0)
		return -1;
	int contact = strcmp(method, "contact_sensors") == 0;
	if (!contact && strcmp(method, "accelerometers") != 0) {
		api_error_set(err, 422, "invalid_value", "params.method",
			      "params.method must be \"accelerometers\" or \"contact_sensors\" (got "
			      "\"%s\")",
			      method);
		return -1;
	}
	if (!(c = json_object()) || !(ch = json_object()))
		goto nomem;
	if (json_object_set_new(c, "upload", json_string(upload)) ||
	    json_object_set_new(c, "method", json_string(method)))
		goto nomem;
	const json_t *calv = json_object_get(params, "calibration");
	int calibrated = calv && !json_is_null(calv);
	if (iw_channels(params, contact, calibrated, &p, ch, err) != 0)
		goto out;
	if (json_object_set(c, "channels", ch))
		goto nomem;
	if (iw_numbers_read(params, contact, ch, &p, c, err) != 0)
		goto out;
	if (calibrated && iw_calibration(calv, contact, &p, &cal, err) != 0)
		goto out;
	if (json_object_set_new(c, "calibration", cal ? cal : json_null()))
		goto nomem_cal;
	cal = NULL;
	*canon = c;
	c = NULL;
	rc = 0;
	goto out;
nomem_cal:
	cal = NULL; /* json_object_set_new released it */
nomem:
	rc = oom(err, k->name);
out:
	json_decref(c);
	json_decref(ch);
	json_decref(cal);
	return rc;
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
	return 1e-6 * cols * (double)API_LOG_MAX_ROWS / 4.0;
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
	if (api_log_read_columns(file, ncols, names, paths, 0, data, &nrows, NULL, err) != 0) {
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
