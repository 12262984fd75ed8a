/* api/kind_identify_surface.c: kind identify.surface (thesis sec. 3.2.6, eq. 3.9-3.11): bit
 * force and displacement (axial) or torque and angle (torsional) from a force and a motion
 * measured at a sensor of the model, read from an uploaded log (upload.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "kind_bar.h"
#include "logfile.h"
#include "params.h"
#include "units.h"
#include "upload.h"

#define SURF_MAX_JITTER 0.01 /* sample-interval spread accepted in the time column */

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

/* params.upload is an upload id (upload.h), read back from the canonical object. */
static int upload_check(const api_param *row, api_pctx *c, api_path *p, api_error *err)
{
	const char *id;
	return api_upload_id_read(c->canon, p, &id, err);
}

/* params.sensor names a sensor component of the model with string below it. */
static int sensor_check(const api_param *row, api_pctx *c, api_path *p, api_error *err)
{
	if (!c->model)
		return 0; /* read without its model (a test of the rows alone): nothing to check against */
	const eng_model *m = &c->model->m;
	const char *sensor = json_string_value(json_object_get(c->canon, "sensor"));
	int found = -1;
	for (int i = 0; i < m->ncomponents; i++)
		if (m->components[i].type == ENG_COMP_SENSOR && strcmp(m->components[i].name, sensor) == 0)
			found = i;
	if (found < 0) {
		api_error_set(err, 422, "invalid_value", "params.sensor",
			      "params.sensor \"%s\" names no sensor component of the model (add {\"type\": "
			      "\"sensor\", \"name\": \"%s\", \"at\": ...} to model.components)",
			      sensor, sensor);
		return -1;
	}
	if (!(m->components[found].at < eng_model_length(m))) {
		api_error_set(err, 422, "invalid_value", "params.sensor",
			      "params.sensor \"%s\" is at the bit: there is no string between it and the bit",
			      sensor);
		return -1;
	}
	return 0;
}

/* channels: exactly one of displacement and acceleration. */
static int channels_check(const api_param *row, api_pctx *c, api_path *p, api_error *err)
{
	int hd = json_object_get(c->canon, "displacement") != NULL,
	    ha = json_object_get(c->canon, "acceleration") != NULL;
	if (hd != ha)
		return 0;
	api_error_set(err, 422, hd ? "invalid_value" : "missing_field", p->s,
		      "%s needs exactly one of displacement and acceleration", p->s);
	return -1;
}

/* A torsional acceleration has no unit in the table: rad/s2 (or "") only. */
static int angacc_check(const api_param *row, api_pctx *c, api_path *p, api_error *err)
{
	const char *u = json_string_value(json_object_get(c->canon, "acceleration"));
	const char *f = json_string_value(api_pctx_get(c, "field"));
	double fac;
	if (!u || !f || strcmp(f, "torsional") != 0)
		return 0;
	size_t old = api_path_key(p, "acceleration");
	int rc = surf_factor(ENG_FIELD_TORSIONAL, 3, u, p->s, &fac, err);
	api_path_pop(p, old);
	return rc;
}

#define BY_FIELD(a, t) .dim_on = "field", .dim_words = API_BAR_FIELDS, .dims = {a, t}
static const api_param_ext u_force = {BY_FIELD(API_DIM_FORCE, API_DIM_TORQUE)},
			   u_disp = {BY_FIELD(API_DIM_LENGTH, API_DIM_ANGLE)},
			   u_acc = {BY_FIELD(API_DIM_ACCELERATION, API_NDIM), .check = angacc_check},
			   upload_ext = {.check = upload_check}, sensor_ext = {.check = sensor_check},
			   channels_ext = {.check = channels_check};
#undef BY_FIELD
#define UNIT(key, ext)                                                                                       \
	{key, API_P_UNIT, API_DIM_NONE, API_P_OPTIONAL | API_P_EXT, 0, API_MAX_STRING_CHARS, 0, API_P_MORE(ext), \
	 NULL, API_P_NOWHERE, "unit of the " key " column"}
static const api_param unit_rows[] = {
    {"time", API_P_UNIT, API_DIM_TIME, API_P_OPTIONAL, 0, API_MAX_STRING_CHARS, 0, NULL, NULL, API_P_NOWHERE,
     "unit of the time column"},
    UNIT("force", u_force), UNIT("displacement", u_disp), UNIT("acceleration", u_acc), API_PARAM_END};
#undef UNIT
#define COLUMN(key, flags, doc)                                                                              \
	{key, API_P_STRING, API_DIM_NONE, flags, 0, API_LOG_MAX_NAME_CHARS, 0, NULL, NULL, API_P_NOWHERE, doc}
/* displacement and acceleration first: which of them is given is checked before the columns */
static const api_param channel_rows[] = {
    COLUMN("displacement", API_P_OPTIONAL, "displacement (axial) or angle (torsional); or acceleration"),
    {"acceleration", API_P_STRING, API_DIM_NONE, API_P_OPTIONAL | API_P_EXT, 0, API_LOG_MAX_NAME_CHARS, 0,
     API_P_MORE(channels_ext), NULL, API_P_NOWHERE, "acceleration at the sensor; or displacement"},
    COLUMN("time", API_P_REQUIRED, "the time column"),
    COLUMN("force", API_P_REQUIRED, "tension (axial) or transmitted torque (torsional) at the sensor"),
    {"units", API_P_OBJECT, API_DIM_NONE, API_P_OPTIONAL, 0, 0, 0, NULL, unit_rows, API_P_NOWHERE,
     "unit per role when the log is not in SI and its header gives none"},
    API_PARAM_END};
#undef COLUMN

const api_param api_identify_surface_params[] = {
    API_BAR_FIELD_ROW("axial: force (tension) and displacement; torsional: torque and angle"),
    {"upload", API_P_STRING, API_DIM_NONE, API_P_REQUIRED | API_P_EXT, 0, API_MAX_UPLOAD_ID_CHARS, 0,
     API_P_MORE(upload_ext), NULL, API_P_NOWHERE, "id of an uploaded CSV or LAS log"},
    {"sensor", API_P_STRING, API_DIM_NONE, API_P_REQUIRED | API_P_EXT, 0, API_MAX_NAME_CHARS, 0,
     API_P_MORE(sensor_ext), NULL, API_P_NOWHERE,
     "name of the model's sensor component where the log was recorded"},
    {"channels", API_P_OBJECT, API_DIM_NONE, API_P_REQUIRED, 0, 0, 0, NULL, channel_rows, API_P_NOWHERE,
     "the log's columns by role"},
    API_PARAM_END};

int api_identify_surface_normalise(const api_kind *k, const api_model *model, const json_t *params,
				   json_t **canon, api_error *err)
{
	api_path p;
	*canon = NULL;
	api_path_init(&p, "params");
	if (!params) {
		api_error_set(err, 422, "missing_field", "params.upload",
			      "params.upload, params.sensor and params.channels are required");
		return -1;
	}
	return api_params_read_model(k->params, model, params, &p, canon, NULL, err);
}

/* Reading costs ~1 us per sample and column, the FFTs of twice the record ~0.2 us per
 * sample, the 2x2 condensation ~1e-6 s per frequency and node; the record length is not known
 * before the run, so the estimate takes the reader's row cap scaled as identify.whirl does. */
double api_identify_surface_cost(const api_kind *k, const api_model *model, const json_t *canon)
{
	(void)k;
	(void)canon;
	double rows = (double)API_LOG_MAX_ROWS / 4.0;
	/* bench/bench_cost.c (synthetic logs of 50k and 200k rows, scaled): 0.4 of the per-row
	 * terms first written here */
	return 1e-2 + 0.4 * rows * (3e-6 + 1e-6 * api_bar_model_nodes(model));
}

/* The wave travel time (s) from a sensor at `at` down to the bit: the last stretch of the
 * identified record before its end needs data after it (zero-padded), so it is flagged. */
static double surf_travel_time(const eng_model *m, eng_field f, double at)
{
	double travel = 0, x = 0;
	for (int i = 0; i < m->nsections; i++) {
		const eng_section *s = &m->sections[i];
		double top = x, bot = x + s->length;
		x = bot;
		if (bot <= at)
			continue;
		double len = bot - fmax(top, at);
		double mod = f == ENG_FIELD_AXIAL ? s->material.youngs_modulus : s->material.shear_modulus;
		travel += len / sqrt(mod / s->material.density);
	}
	return travel;
}

/* The time column t[0..n) is uniformly sampled within SURF_MAX_JITTER of its mean step *dt. */
static int surf_uniform(const api_kind *k, const double *t, size_t n, double *dt, api_error *err)
{
	*dt = (t[n - 1] - t[0]) / (double)(n - 1);
	if (!(*dt > 0)) {
		api_error_set(err, 422, "invalid_log", "params.channels.time",
			      "%s: the time column must increase", k->name);
		return -1;
	}
	for (size_t j = 1; j < n; j++) {
		double h = t[j] - t[j - 1];
		if (fabs(h - *dt) > SURF_MAX_JITTER * *dt) {
			api_error_set(
			    err, 422, "invalid_log", "params.channels.time",
			    "%s: the log must be uniformly sampled (row %zu: step %.6g s, mean %.6g s)",
			    k->name, j + 1, h, *dt);
			return -1;
		}
	}
	return 0;
}

int api_identify_surface_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
			     api_error *err)
{
	const api_model *model = ctx->model;
	const char *uploads_dir = ctx->uploads_dir;
	const eng_control *ctl = ctx->ctl;
	eng_field f = api_bar_canon_field(canon);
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
	if (api_upload_file(uploads_dir, json_string_value(json_object_get(canon, "upload")), file,
			    sizeof file, err) != 0)
		goto out;
	for (int i = 0; i < 3; i++) {
		names[i] = json_string_value(json_object_get(ch, SURF_ROLES[roles[i]]));
		paths[i] = role_path[roles[i]];
	}
	if (api_upload_read_columns(file, 3, names, paths, 0, 0, data, &nrows, &info, err) != 0)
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
	double t0 = data[0][0], dt;
	if (surf_uniform(k, data[0], nrows, &dt, err) != 0)
		goto out;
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
	double travel = surf_travel_time(&model->m, f, at);
	res = json_pack(
	    "{s:s,s:s,s:f,s:o,s:o,s:o,s:f,s:f,s:I,s:f,s:{s:s,s:s,s:s}}", "field",
	    API_BAR_FIELDS[f == ENG_FIELD_AXIAL ? 0 : 1], "sensor", sensor, "sensor_at_m", at, "time_s",
	    api_json_doubles(r->time_s, r->n, 1.0), "bit_force", api_json_doubles(r->bit_force, r->n, 1.0),
	    "bit_displacement", api_json_doubles(r->bit_displacement, r->n, 1.0), "dt_s", dt, "df_hz",
	    r->df_hz, "nfft", (json_int_t)r->nfft, "reliable_until_s", t0 + dt * (double)(nrows - 1) - travel,
	    "units", "time_s", "s", "bit_force",
	    f == ENG_FIELD_AXIAL ? "N, external force on the bit, positive down"
				 : "N*m, external torque on the bit, positive in the sense of rotation",
	    "bit_displacement", f == ENG_FIELD_AXIAL ? "m, positive down" : "rad");
	if (!res) {
		api_bar_oom(err, k->name);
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
	return api_bar_arrays_csv(result, 3, cols, b, k->name, err);
}
