/* api/kind_modal.c: kinds modal.axial and modal.torsional: natural frequencies, shapes,
 * modal masses and stiffnesses of the bar model (thesis ch. 3) through eng_modal_bar.
 *
 * What the kinds use of the model: sections (E, G, density), shock subs (their axial or
 * torsional spring-damper), masses (mass or inertia), top and bit ends of the field, bit
 * mass (axial) or inertia (torsional). What they ignore, listed in the result's "ignored":
 * the other field's ends and component values, lateral boundaries, stabilizers (lateral
 * springs: they only place a node), mud (its added mass, eq. 4.12, is lateral), curvature,
 * and damping (natural frequencies are those of the undamped string).
 * A string free at both ends has a rigid-body mode, reported at 0 Hz as mode 1. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "bar.h"
#include "kinds.h"
#include "params.h"
#include "units.h"

const api_param api_modal_bar_params[] = {
    {"modes", API_P_INT, API_DIM_NONE, 0, 1, API_MAX_MODES, API_DEFAULT_MODES, NULL, NULL,
     API_P_AT(eng_modal_params, modes), "how many natural frequencies, lowest first"},
    {"shape_points", API_P_INT, API_DIM_NONE, 0, API_MIN_SHAPE_POINTS, API_MAX_SHAPE_POINTS,
     API_DEFAULT_SHAPE_POINTS, NULL, NULL, API_P_AT(eng_modal_params, shape_points),
     "points of each mode shape along the string; modes x shape_points <= 200000"},
    {"max_frequency", API_P_QUANTITY, API_DIM_FREQUENCY, API_P_NULL_DEFAULT | API_P_LO_OPEN, 0,
     API_MAX_FREQUENCY_BAR_HZ, 0, NULL, NULL, API_P_AT(eng_modal_params, max_frequency),
     "upper end of the band; modes above it are not reported (null: the first `modes`)"},
    API_PARAM_END};

const char api_modal_axial_example[] =
    "{\"kind\":\"modal.axial\",\"model\":{"
    "\"material\":{\"youngs_modulus\":\"210 GPa\",\"shear_modulus\":\"81 GPa\","
    "\"density\":\"7800 kg/m3\",\"poisson_ratio\":0.3},"
    "\"sections\":["
    "{\"name\":\"s1\",\"length\":\"5 m\",\"outer_diameter\":\"12 in\",\"inner_diameter\":\"2.8 in\"},"
    "{\"name\":\"s2\",\"length\":\"5 m\",\"outer_diameter\":\"8 in\",\"inner_diameter\":\"2.8 in\"},"
    "{\"name\":\"s3\",\"length\":\"200 m\",\"outer_diameter\":\"5 in\",\"inner_diameter\":\"2.8 in\"},"
    "{\"name\":\"s4\",\"length\":\"200 m\",\"outer_diameter\":\"6 in\",\"inner_diameter\":\"2.8 in\"},"
    "{\"name\":\"s5\",\"length\":\"50 m\",\"outer_diameter\":\"8 in\",\"inner_diameter\":\"2.8 in\"},"
    "{\"name\":\"s6\",\"length\":\"40 m\",\"outer_diameter\":\"9 in\",\"inner_diameter\":\"2.8 in\"},"
    "{\"name\":\"s7\",\"length\":\"30 m\",\"outer_diameter\":\"11 in\",\"inner_diameter\":\"2.8 in\"}],"
    "\"top\":{\"axial\":{\"mass\":\"23765 kg\",\"stiffness\":\"1e7 N/m\",\"damping\":\"40000 N*s/m\"}},"
    "\"bit\":{\"axial\":\"free\"}},"
    "\"params\":{\"modes\":7,\"max_frequency\":\"30 Hz\"}}";

const char api_modal_torsional_example[] =
    "{\"kind\":\"modal.torsional\",\"model\":{"
    "\"material\":{\"youngs_modulus\":\"210 GPa\",\"shear_modulus\":\"81 GPa\","
    "\"density\":\"7800 kg/m3\",\"poisson_ratio\":0.3},"
    "\"sections\":["
    "{\"name\":\"s1\",\"length\":\"5 m\",\"outer_diameter\":\"12 in\",\"inner_diameter\":\"2.8 in\"},"
    "{\"name\":\"s2\",\"length\":\"5 m\",\"outer_diameter\":\"8 in\",\"inner_diameter\":\"2.8 in\"},"
    "{\"name\":\"s3\",\"length\":\"200 m\",\"outer_diameter\":\"5 in\",\"inner_diameter\":\"2.8 in\"},"
    "{\"name\":\"s4\",\"length\":\"200 m\",\"outer_diameter\":\"6 in\",\"inner_diameter\":\"2.8 in\"},"
    "{\"name\":\"s5\",\"length\":\"50 m\",\"outer_diameter\":\"8 in\",\"inner_diameter\":\"2.8 in\"},"
    "{\"name\":\"s6\",\"length\":\"40 m\",\"outer_diameter\":\"9 in\",\"inner_diameter\":\"2.8 in\"},"
    "{\"name\":\"s7\",\"length\":\"30 m\",\"outer_diameter\":\"11 in\",\"inner_diameter\":\"2.8 in\"}],"
    "\"top\":{\"torsional\":{\"inertia\":\"2000 kg*m2\",\"stiffness\":\"400 N*m/rad\","
    "\"damping\":\"8000 N*m*s/rad\"}},"
    "\"bit\":{\"torsional\":\"free\"}},"
    "\"params\":{\"modes\":7,\"max_frequency\":\"17 Hz\"}}";

static eng_field kind_field(const api_kind *k)
{
	return *(const eng_field *)k->data;
}

int api_modal_bar_normalise(const api_kind *k, const api_model *model, const json_t *params, json_t **canon,
			    api_error *err)
{
	api_path p;
	eng_modal_params mp;
	int rc = -1;
	(void)model;
	api_path_init(&p, "params");
	if (api_params_read(k->params, params, &p, canon, &mp, err) != 0)
		goto out;
	if ((long)mp.modes * mp.shape_points > API_MAX_SHAPE_VALUES) {
		api_error_set(err, 422, "limit_exceeded", "params.shape_points",
			      "modes x shape_points is %ld; at most %d shape values are returned "
			      "(lower shape_points)",
			      (long)mp.modes * mp.shape_points, API_MAX_SHAPE_VALUES);
		json_decref(*canon);
		*canon = NULL;
		goto out;
	}
	rc = 0;
out:
	return rc;
}

/* Model of the work (seconds, one core): each mode costs a Wittrick-Williams count and a
 * bisection over the chain, linear in its nodes, plus the shape points. Measured on the
 * 2-core build machine (Dec 2026): 4.2e-6 s per mode and node (200 modes of a 2000-section
 * string: 1.7 s); the coefficients carry a factor 2.4 of margin for a loaded machine. With
 * the api limits the largest modal job is then about 4 s, so only a server cap below that
 * can make these kinds "too_costly". */
double api_modal_bar_cost(const api_kind *k, const api_model *model, const json_t *canon)
{
	double nodes = model->m.nsections + model->m.ncomponents + 2.0;
	double modes = (double)json_integer_value(json_object_get(canon, "modes"));
	double points = (double)json_integer_value(json_object_get(canon, "shape_points"));
	(void)k;
	return 1e-3 + modes * nodes * 1e-5 + modes * points * 1e-6;
}

/* The model parts this field does not use, as request paths (see the file comment). */
static json_t *ignored_parts(const eng_model *m, eng_field f, int *oom)
{
	json_t *l = json_array();
	int ax = f == ENG_FIELD_AXIAL;
	if (!l) {
		*oom = 1;
		return NULL;
	}
	api_ignore_path(l, ax ? api_end1_set(&m->top.torsional) : api_end1_set(&m->top.axial),
			ax ? "model.top.torsional" : "model.top.axial", -1, oom);
	api_ignore_path(l, m->top.lateral.kind != ENG_LAT_FREE, "model.top.lateral", -1, oom);
	api_ignore_path(l, ax ? api_end1_set(&m->bit.torsional) : api_end1_set(&m->bit.axial),
			ax ? "model.bit.torsional" : "model.bit.axial", -1, oom);
	api_ignore_path(l, ax ? m->bit.inertia != 0 : m->bit.mass != 0,
			ax ? "model.bit.inertia" : "model.bit.mass", -1, oom);
	api_ignore_path(l, m->bit.lateral.kind != ENG_LAT_FREE, "model.bit.lateral", -1, oom);
	api_ignore_path(l, m->mud.present, "model.mud", -1, oom);
	api_ignore_path(l, m->curvature.present, "model.curvature", -1, oom);
	api_ignore_path(l, m->damping.model != ENG_DAMP_NONE, "model.damping", -1, oom);
	for (int i = 0; i < m->ncomponents; i++) {
		const eng_component *c = &m->components[i];
		api_ignore_path(l, c->type == ENG_COMP_STABILIZER, "", i, oom);
		if (c->type == ENG_COMP_SHOCK_SUB && ax) {
			api_ignore_path(l, !isinf(c->torsional_stiffness), ".torsional_stiffness", i, oom);
			api_ignore_path(l, c->torsional_damping != 0, ".torsional_damping", i, oom);
		}
		if (c->type == ENG_COMP_SHOCK_SUB && !ax) {
			api_ignore_path(l, 1, ".stiffness", i, oom);
			api_ignore_path(l, c->damping != 0, ".damping", i, oom);
		}
		if (c->type == ENG_COMP_MASS)
			api_ignore_path(l, ax ? c->inertia != 0 : c->mass != 0, ax ? ".inertia" : ".mass", i,
					oom);
	}
	return l;
}

int api_modal_bar_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
		      api_error *err)
{
	const api_model *model = ctx->model;
	const eng_control *ctl = ctx->ctl;
	eng_field f = kind_field(k);
	int ax = f == ENG_FIELD_AXIAL;
	eng_modal_result *r = NULL;
	eng_modal_params mp;
	json_t *res = NULL, *modes = NULL;
	int rc = -1, oom = 0, st;

	*result = NULL;
	memset(&mp, 0, sizeof mp);
	api_params_copy(k->params, canon, &mp);
	mp.rtol = 0; /* the engine's 1e-10 */
	st = eng_modal_bar(&model->m, f, &mp, ctl, &r);
	if (st != ENG_OK) {
		api_error_engine(err, st, k->name);
		goto out;
	}
	if (!(modes = json_array()))
		goto oom;
	for (int i = 0; i < r->nmodes; i++) {
		const eng_mode *m = &r->modes[i];
		json_t *shape = json_pack("{s:o,s:o}", "at_m", api_json_doubles(m->at_m, m->npoints, 1.0),
					  "value", api_json_doubles(m->value, m->npoints, 1.0));
		json_t *row = json_pack("{s:i,s:f,s:f,s:f,s:o}", "index", m->index, "frequency_hz",
					m->frequency_hz, "modal_mass", m->modal_mass, "modal_stiffness",
					m->modal_stiffness, "shape", shape);
		if (!row || json_array_append_new(modes, row) != 0)
			goto oom;
	}
	res = json_pack("{s:s,s:o,s:i,s:f,s:b}", "field", ax ? "axial" : "torsional", "modes", modes,
			"count_below_max", r->count_below_max, "max_frequency_hz", r->max_frequency_hz,
			"truncated", r->truncated);
	modes = NULL;
	if (!res)
		goto oom;
	json_t *units =
	    json_pack("{s:s,s:s,s:s,s:s,s:s}", "frequency_hz", "Hz", "modal_mass", ax ? "kg" : "kg*m2",
		      "modal_stiffness", ax ? "N/m" : "N*m/rad", "shape.at_m", "m", "shape.value",
		      ax ? "m, normalised to max |value| = 1" : "rad, normalised to max |value| = 1");
	if (!units || json_object_set_new(res, "units", units) != 0)
		goto oom;
	json_t *ign = ignored_parts(&model->m, f, &oom);
	if (!ign || oom || json_object_set_new(res, "ignored", ign) != 0)
		goto oom;
	*result = res;
	res = NULL;
	rc = 0;
	goto out;
oom:
	api_error_set(err, 500, "engine_error", "", "%s: out of memory building the result", k->name);
out:
	json_decref(modes);
	json_decref(res);
	eng_modal_result_free(r);
	return rc;
}

int api_modal_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err)
{
	const json_t *modes = json_object_get(result, "modes");
	size_t i;
	json_t *m;
	if (!json_is_array(modes)) {
		api_error_set(err, 422, "invalid_value", "modes", "the result has no modes array");
		return -1;
	}
	/* lateral modes say their whirl direction: one more column */
	int whirl = json_is_string(json_object_get(json_array_get(modes, 0), "whirl"));
	api_buf_printf(b, "index,frequency_hz,%smodal_mass,modal_stiffness\n", whirl ? "whirl," : "");
	json_array_foreach(modes, i, m)
	{
		const char *w = json_string_value(json_object_get(m, "whirl"));
		api_buf_printf(b, "%lld,%.12g,%s%s%.12g,%.12g\n",
			       (long long)json_integer_value(json_object_get(m, "index")),
			       json_number_value(json_object_get(m, "frequency_hz")),
			       whirl ? (w ? w : "") : "", whirl ? "," : "",
			       json_number_value(json_object_get(m, "modal_mass")),
			       json_number_value(json_object_get(m, "modal_stiffness")));
	}
	if (b->failed) {
		api_error_set(err, 500, "engine_error", "", "%s: the table is too large", k->name);
		return -1;
	}
	return 0;
}
