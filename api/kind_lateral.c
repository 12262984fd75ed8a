/* api/kind_lateral.c: kinds modal.lateral, campbell.lateral and buckling (thesis ch. 4,
 * DESIGN 5.4) through engine/lateral.h.
 *
 * What the kinds use of the model: sections (E, G, density, shear coefficient), stabilizers
 * (lateral spring, or "rigid": a fixed lateral displacement), mass components (lateral
 * mass), the lateral ends (Fig. 4.7), the bit mass (eq. 4.11), mud (added mass, eq. 4.12,
 * and buoyancy of the distributed load) and curvature (App. C; in-plane, so modal.lateral
 * refuses it with rpm > 0, and buckling ignores it). What they ignore, listed in the
 * result's "ignored": the axial and torsional ends, shock subs, inertias of mass components,
 * the stabilizers' damping and the damping model (natural frequencies and critical loads
 * are those of the undamped string).
 * Parameters: rpm is a number of rev/min or a frequency ("2 Hz", "120 rpm"); wob and loads
 * are forces; axial_load "uniform" (the WOB all along) or "distributed" (relieved upward by
 * the buoyed weight of the string below each point). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "kind_lateral.h"
#include "kinds.h"
#include "lateral.h"
#include "params.h"
#include "units.h"

/* ---- Limits of the lateral kinds ---------------------------------------------------------
 * All caps of modal.lateral, campbell.lateral and buckling in one block, each with why. They
 * stay here (not in api/limits.h, a shared header) because no other kind uses them; the
 * generic caps (modes, shape points, shape values) come from api/limits.h. */
#define LAT_MAX_RPM		   3000.0 /* drilling runs at 60-400 rpm; turbines and tests above */
#define LAT_MAX_FREQUENCY_HZ	   500.0  /* BHA lateral modes of interest lie below 50 Hz */
#define LAT_MAX_FORCE_N		   1e8	  /* 10 000 t: beyond any rig */
#define LAT_MAX_SWEEP_POINTS	   200	  /* points of a Campbell sweep */
#define LAT_MAX_CAMPBELL_MODES	   40	  /* curves per Campbell diagram */
#define LAT_DEFAULT_CAMPBELL_SHAPE 41	  /* shape samples for the MAC tracking */
#define LAT_MAX_CAMPBELL_SHAPE	   501	  /* MAC samples: 12 per wavelength of the 40th mode */
#define LAT_MAX_LOADS		   50	  /* critical loads per buckling job */
/* curvature radius >= 10 outer diameters: a tighter bend strains the section past 5 % (far
 * beyond yield) and leaves the slender curved-beam theory of App. C (R >> section) */
#define LAT_MIN_RADIUS_DIAMETERS 10.0
/* Cost model (api_*_cost, seconds on one core), measured on the 2-core build machine, Dec
 * 2026, through api_job_run on the Table 4.1 BHA: 10 modes 8 ms (uniform) and 18 ms
 * (distributed WOB, ~210 nodes); a 41-speed Campbell 84 ms (0.73 s distributed); 20 critical
 * loads under the own weight 65 ms. The constants overestimate each of these by 2-11x, a
 * margin for a loaded machine (measured times there were up to 2.5x longer). */
#define LAT_COST_JOB	    1e-3 /* parse, chain build, result */
#define LAT_COST_MODE	    1e-3 /* per mode and whirl direction: bracketing, refinement */
#define LAT_COST_MODE_NODE  4e-5 /* ... and per chain node of each of those counts */
#define LAT_COST_SHAPE_NODE 1e-5 /* per mode and shape chain node: recovery */
/* ----------------------------------------------------------------------------------------- */

static const char *const AXIAL_LOADS[] = {"uniform", "distributed", NULL};

const char api_modal_lateral_schema[] =
    "{\"$schema\":\"https://json-schema.org/draft/2020-12/schema\",\"type\":\"object\","
    "\"additionalProperties\":false,\"properties\":{"
    "\"modes\":{\"type\":\"integer\",\"minimum\":1,\"maximum\":200,\"default\":10,"
    "\"description\":\"how many natural frequencies, lowest first (forward and backward whirl "
    "counted separately when rotating)\"},"
    "\"max_frequency\":{\"type\":[\"number\",\"string\",\"null\"],\"default\":null,"
    "\"description\":\"upper end of the band (Hz, or a frequency with its unit; at most 500 Hz)\"},"
    "\"shape_points\":{\"type\":\"integer\",\"minimum\":2,\"maximum\":5001,\"default\":201},"
    "\"rpm\":{\"type\":[\"number\",\"string\"],\"default\":0,"
    "\"description\":\"rotation speed: rev/min, or a frequency (\\\"2 Hz\\\"); > 0 gives "
    "forward and backward whirl (gyroscopic terms)\"},"
    "\"wob\":{\"type\":[\"number\",\"string\"],\"default\":0,"
    "\"description\":\"weight on bit: axial compression at the bit (N, or a force)\"},"
    "\"axial_load\":{\"enum\":[\"uniform\",\"distributed\"],\"default\":\"uniform\","
    "\"description\":\"uniform: the WOB all along; distributed: relieved upward by the "
    "buoyed weight of the string below\"}}}";

const char api_modal_lateral_example[] =
    "{\"kind\":\"modal.lateral\",\"model\":{"
    "\"material\":{\"youngs_modulus\":\"210 GPa\",\"shear_modulus\":\"81 GPa\","
    "\"density\":\"7800 kg/m3\",\"poisson_ratio\":0.3,\"shear_coefficient\":0.5},"
    "\"sections\":["
    "{\"name\":\"c1\",\"length\":\"3.81 m\",\"outer_diameter\":\"0.17145 m\",\"inner_diameter\":\"0.142876 "
    "m\"},"
    "{\"name\":\"c2\",\"length\":\"19.812 m\",\"outer_diameter\":\"0.17145 m\",\"inner_diameter\":\"0.142876 "
    "m\"},"
    "{\"name\":\"c3\",\"length\":\"10.67 m\",\"outer_diameter\":\"0.17145 m\",\"inner_diameter\":\"0.142876 "
    "m\"},"
    "{\"name\":\"c4\",\"length\":\"10.67 m\",\"outer_diameter\":\"0.2032 m\",\"inner_diameter\":\"0.142876 "
    "m\"},"
    "{\"name\":\"c5\",\"length\":\"6.238 m\",\"outer_diameter\":\"0.2032 m\",\"inner_diameter\":\"0.142876 "
    "m\"}],"
    "\"components\":["
    "{\"type\":\"stabilizer\",\"at\":\"3.81 m\",\"stiffness\":\"1e6 N/m\"},"
    "{\"type\":\"stabilizer\",\"at\":\"23.622 m\",\"stiffness\":\"1e6 N/m\"},"
    "{\"type\":\"stabilizer\",\"at\":\"34.292 m\",\"stiffness\":\"1e6 N/m\"},"
    "{\"type\":\"stabilizer\",\"at\":\"44.962 m\",\"stiffness\":\"1e6 N/m\"}],"
    "\"top\":{\"lateral\":{\"boundary\":\"clamped\"}},\"bit\":{\"mass\":\"0 kg\",\"lateral\":\"free\"}},"
    "\"params\":{\"modes\":6,\"rpm\":0,\"wob\":\"20000 kgf\"}}";

const char api_campbell_lateral_schema[] =
    "{\"$schema\":\"https://json-schema.org/draft/2020-12/schema\",\"type\":\"object\","
    "\"additionalProperties\":false,\"required\":[\"sweep\",\"from\",\"to\"],\"properties\":{"
    "\"sweep\":{\"enum\":[\"rpm\",\"wob\"],\"description\":\"what varies along the diagram\"},"
    "\"from\":{\"type\":[\"number\",\"string\"],\"description\":\"first value (rpm: rev/min "
    "or a frequency; wob: N or a force)\"},"
    "\"to\":{\"type\":[\"number\",\"string\"],\"description\":\"last value\"},"
    "\"points\":{\"type\":\"integer\",\"minimum\":2,\"maximum\":200,\"default\":21},"
    "\"modes\":{\"type\":\"integer\",\"minimum\":1,\"maximum\":40,\"default\":6,"
    "\"description\":\"frequencies per point (forward and backward counted separately)\"},"
    "\"rpm\":{\"type\":[\"number\",\"string\"],\"default\":0,\"description\":\"fixed rpm of a WOB sweep\"},"
    "\"wob\":{\"type\":[\"number\",\"string\"],\"default\":0,\"description\":\"fixed WOB of an rpm sweep\"},"
    "\"axial_load\":{\"enum\":[\"uniform\",\"distributed\"],\"default\":\"uniform\"},"
    "\"shape_points\":{\"type\":\"integer\",\"minimum\":5,\"maximum\":501,\"default\":41,"
    "\"description\":\"mode-shape samples used to track the modes (MAC)\"}}}";

const char api_campbell_lateral_example[] =
    "{\"kind\":\"campbell.lateral\",\"model\":{"
    "\"material\":{\"youngs_modulus\":\"210 GPa\",\"shear_modulus\":\"81 GPa\","
    "\"density\":\"7800 kg/m3\"},"
    "\"sections\":["
    "{\"name\":\"c1\",\"length\":\"23.622 m\",\"outer_diameter\":\"0.17145 m\",\"inner_diameter\":\"0.142876 "
    "m\"},"
    "{\"name\":\"c2\",\"length\":\"27.578 m\",\"outer_diameter\":\"0.2032 m\",\"inner_diameter\":\"0.142876 "
    "m\"}],"
    "\"components\":[{\"type\":\"stabilizer\",\"at\":\"23.622 m\",\"stiffness\":\"1e6 N/m\"}],"
    "\"top\":{\"lateral\":{\"boundary\":\"clamped\"}},\"bit\":{\"lateral\":\"free\"}},"
    "\"params\":{\"sweep\":\"rpm\",\"from\":0,\"to\":\"400 rpm\",\"points\":9,\"modes\":6}}";

const char api_buckling_schema[] =
    "{\"$schema\":\"https://json-schema.org/draft/2020-12/schema\",\"type\":\"object\","
    "\"additionalProperties\":false,\"properties\":{"
    "\"loads\":{\"type\":\"integer\",\"minimum\":1,\"maximum\":50,\"default\":4,"
    "\"description\":\"how many critical loads (WOB at the bit), lowest first\"},"
    "\"max_load\":{\"type\":[\"number\",\"string\",\"null\"],\"default\":null,"
    "\"description\":\"upper end of the searched loads (N or a force)\"},"
    "\"axial_load\":{\"enum\":[\"uniform\",\"distributed\"],\"default\":\"distributed\","
    "\"description\":\"distributed: the compression is relieved upward by the buoyed weight "
    "of the string below (sec. 4.3.1)\"},"
    "\"top_follows_wob\":{\"type\":\"boolean\",\"default\":false,"
    "\"description\":\"eq. 4.21: the first (top) section is as long as makes the string's "
    "buoyed weight equal the WOB; components keep their distance from the bit\"},"
    "\"shape_points\":{\"type\":\"integer\",\"minimum\":2,\"maximum\":5001,\"default\":201}}}";

const char api_buckling_example[] =
    "{\"kind\":\"buckling\",\"model\":{"
    "\"material\":{\"youngs_modulus\":\"210 GPa\",\"shear_modulus\":\"81 GPa\","
    "\"density\":\"7800 kg/m3\"},"
    "\"sections\":["
    "{\"name\":\"L3\",\"length\":\"40 m\",\"outer_diameter\":\"0.2032 m\",\"inner_diameter\":\"0.14286 m\"},"
    "{\"name\":\"L2\",\"length\":\"20 m\",\"outer_diameter\":\"0.2286 m\",\"inner_diameter\":\"0.14286 m\"},"
    "{\"name\":\"L1\",\"length\":\"10 m\",\"outer_diameter\":\"0.2794 m\",\"inner_diameter\":\"0.14286 m\"}],"
    "\"components\":[{\"type\":\"stabilizer\",\"at\":\"68.5 m\",\"stiffness\":\"1e6 N/m\"},"
    "{\"type\":\"stabilizer\",\"at\":\"48.7 m\",\"stiffness\":\"1e6 N/m\"}],"
    "\"top\":{\"lateral\":{\"boundary\":\"clamped\"}},\"bit\":{\"lateral\":\"pinned\"}},"
    "\"params\":{\"loads\":4,\"top_follows_wob\":true}}";

/* ---- readers --------------------------------------------------------------------------- */

/* rpm: a plain number is rev/min, a string a frequency with its unit. */
static int get_rpm(const json_t *obj, const char *key, double def, api_path *p, double *out, api_error *err)
{
	const json_t *v = json_object_get(obj, key);
	*out = def;
	if (!v)
		return 0;
	size_t old = api_path_key(p, key);
	int rc = 0;
	if (json_is_number(v)) {
		*out = json_number_value(v);
		if (!isfinite(*out))
			rc = -1;
	} else {
		double hz = 0;
		rc = api_quantity(v, API_DIM_FREQUENCY, 0, p->s, &hz, err);
		*out = api_round_sig(hz * 60.0);
	}
	if (rc == 0 && !(*out >= 0 && *out <= LAT_MAX_RPM)) {
		api_error_set(err, 422, "invalid_value", p->s,
			      "%s must lie in [0, %g] rev/min (got %g rev/min)", p->s, LAT_MAX_RPM, *out);
		rc = -1;
	} else if (rc != 0 && json_is_number(v)) {
		api_error_set(err, 422, "invalid_value", p->s, "%s must be a finite number", p->s);
	}
	api_path_pop(p, old);
	return rc;
}

static int get_enum(const json_t *obj, const char *key, const char *const *words, int def, api_path *p,
		    int *out, api_error *err)
{
	const char *s = NULL;
	*out = def;
	if (!json_object_get(obj, key))
		return 0;
	if (api_get_string(obj, key, NULL, 32, p, &s, err) != 0)
		return -1;
	for (int i = 0; words[i]; i++)
		if (strcmp(words[i], s) == 0) {
			*out = i;
			return 0;
		}
	size_t old = api_path_key(p, key);
	api_error_set(err, 422, "invalid_value", p->s, "%s must be one of %s%s%s (got \"%s\")", p->s,
		      words[0], words[1] ? ", " : "", words[1] ? words[1] : "", s);
	api_path_pop(p, old);
	return -1;
}

/* The model parts the lateral kinds do not use (see the file comment). */
static json_t *ignored_parts(const eng_model *m, int buckling, int *oom)
{
	json_t *l = json_array();
	if (!l) {
		*oom = 1;
		return NULL;
	}
	api_ignore_path(l, api_end1_set(&m->top.axial), "model.top.axial", -1, oom);
	api_ignore_path(l, api_end1_set(&m->top.torsional), "model.top.torsional", -1, oom);
	api_ignore_path(l, api_end1_set(&m->bit.axial), "model.bit.axial", -1, oom);
	api_ignore_path(l, api_end1_set(&m->bit.torsional), "model.bit.torsional", -1, oom);
	api_ignore_path(l, m->bit.inertia != 0, "model.bit.inertia", -1, oom);
	api_ignore_path(l, buckling && m->bit.mass != 0, "model.bit.mass", -1, oom);
	api_ignore_path(l, buckling && m->curvature.present, "model.curvature", -1, oom);
	api_ignore_path(l, m->damping.model != ENG_DAMP_NONE, "model.damping", -1, oom);
	for (int i = 0; i < m->ncomponents; i++) {
		const eng_component *c = &m->components[i];
		api_ignore_path(l, c->type == ENG_COMP_SHOCK_SUB, "", i, oom);
		api_ignore_path(l, c->type == ENG_COMP_STABILIZER && c->damping != 0, ".damping", i, oom);
		api_ignore_path(l, c->type == ENG_COMP_MASS && c->inertia != 0, ".inertia", i, oom);
		api_ignore_path(l, buckling && c->type == ENG_COMP_MASS && c->mass != 0, ".mass", i, oom);
	}
	return l;
}

static int oom_error(const api_kind *k, api_error *err)
{
	api_error_set(err, 500, "engine_error", "", "%s: out of memory building the result", k->name);
	return -1;
}

/* Engine status to a message a drilling engineer can act on; wob_path names the parameter
 * that set the compression (params.wob, or params.to of a WOB sweep). */
static void lateral_engine_error(const api_kind *k, int st, const char *wob_path, api_error *err)
{
	if (st == ENG_EUNSUPPORTED)
		api_error_set(err, 422, "invalid_value", wob_path,
			      "%s: the BHA is buckled under this WOB (its static lateral stiffness "
			      "is not positive): lower %s below the first critical load, which the "
			      "buckling kind finds",
			      k->name, wob_path);
	else
		api_error_engine(err, st, k->name);
}

/* The curvature radius (App. C) against the sections it bends (modal and Campbell kinds). */
static int check_curvature(const api_kind *k, const api_model *model, api_error *err)
{
	const eng_model *m = &model->m;
	if (!m->curvature.present)
		return 0;
	double R = eng_lateral_radius(m), dmax = 0;
	int imax = 0;
	for (int i = 0; i < m->nsections; i++)
		if (m->sections[i].outer_diameter > dmax) {
			dmax = m->sections[i].outer_diameter;
			imax = i;
		}
	if (R >= LAT_MIN_RADIUS_DIAMETERS * dmax)
		return 0;
	api_error_set(err, 422, "invalid_value",
		      m->curvature.radius > 0 ? "model.curvature.radius" : "model.curvature.ratio",
		      "%s: the radius of curvature (%.6g m) must be at least %g outer diameters of "
		      "model.sections[%d] (%.6g m): a bend that tight is not a slender curved beam "
		      "(App. C) and strains the steel far past yield",
		      k->name, R, LAT_MIN_RADIUS_DIAMETERS, imax, LAT_MIN_RADIUS_DIAMETERS * dmax);
	return -1;
}

static double model_nodes(const api_model *model, int distributed)
{
	/* sections, components, ends; a distributed load adds up to 200 sub-elements */
	return model->m.nsections + model->m.ncomponents + 2.0 + (distributed ? 200.0 : 0.0);
}

/* ---- modal.lateral --------------------------------------------------------------------- */

int api_modal_lateral_normalise(const api_kind *k, const api_model *model, const json_t *params,
				json_t **canon, api_error *err)
{
	static const char *const keys[] = {
	    "modes", "max_frequency", "shape_points", "rpm", "wob", "axial_load", NULL};
	api_path p;
	int modes, points, al;
	double fmax = 0, rpm, wob;
	*canon = NULL;
	api_path_init(&p, "params");
	if (params && api_check_object(params, keys, &p, err) != 0)
		return -1;
	if (api_get_int(params, "modes", API_DEFAULT_MODES, 1, API_MAX_MODES, &p, &modes, err) != 0 ||
	    api_get_int(params, "shape_points", API_DEFAULT_SHAPE_POINTS, API_MIN_SHAPE_POINTS,
			API_MAX_SHAPE_POINTS, &p, &points, err) != 0 ||
	    get_rpm(params, "rpm", 0, &p, &rpm, err) != 0 ||
	    api_get_quantity(params, "wob", API_DIM_FORCE, API_P_HI_INVALID, -LAT_MAX_FORCE_N,
			     LAT_MAX_FORCE_N, 0, &p, &wob, NULL, err) != 0 ||
	    get_enum(params, "axial_load", AXIAL_LOADS, 0, &p, &al, err) != 0)
		return -1;
	const json_t *fv = json_object_get(params, "max_frequency");
	if (fv && !json_is_null(fv) &&
	    api_get_quantity(params, "max_frequency", API_DIM_FREQUENCY, API_P_HI_INVALID, 1e-6,
			     LAT_MAX_FREQUENCY_HZ, 0, &p, &fmax, NULL, err) != 0)
		return -1;
	if ((long)modes * points > API_MAX_SHAPE_VALUES) {
		size_t old = api_path_key(&p, "shape_points");
		api_error_set(err, 422, "limit_exceeded", p.s,
			      "modes x shape_points is %ld; at most %d shape values are returned "
			      "(lower shape_points)",
			      (long)modes * points, API_MAX_SHAPE_VALUES);
		api_path_pop(&p, old);
		return -1;
	}
	if (check_curvature(k, model, err) != 0)
		return -1;
	if (model->m.curvature.present && rpm != 0) {
		size_t old = api_path_key(&p, "rpm");
		api_error_set(err, 422, "invalid_value", p.s,
			      "%s: the curved BHA (model.curvature) is analysed in its plane without "
			      "rotation (thesis sec. 4.2.7 c): set params.rpm to 0 or drop the curvature",
			      k->name);
		api_path_pop(&p, old);
		return -1;
	}
	*canon = json_pack("{s:i,s:i,s:o,s:f,s:f,s:s}", "modes", modes, "shape_points", points,
			   "max_frequency", fmax > 0 ? json_real(fmax) : json_null(), "rpm", rpm, "wob", wob,
			   "axial_load", AXIAL_LOADS[al]);
	if (!*canon) {
		api_error_set(err, 500, "out_of_memory", "params", "out of memory reading params");
		return -1;
	}
	return 0;
}

static void lateral_params_from(const json_t *canon, const api_model *model, eng_lateral_params *lp)
{
	const json_t *fv = json_object_get(canon, "max_frequency");
	memset(lp, 0, sizeof *lp);
	lp->modes = (int)json_integer_value(json_object_get(canon, "modes"));
	lp->shape_points = (int)json_integer_value(json_object_get(canon, "shape_points"));
	lp->max_frequency = json_is_number(fv) ? json_number_value(fv) : 0.0;
	lp->rpm = json_number_value(json_object_get(canon, "rpm"));
	lp->wob = json_number_value(json_object_get(canon, "wob"));
	lp->axial_load = strcmp(json_string_value(json_object_get(canon, "axial_load")), "distributed") == 0
			     ? ENG_LOAD_DISTRIBUTED
			     : ENG_LOAD_UNIFORM;
	lp->use_curvature = model->m.curvature.present;
}

static const char *whirl_name(int w)
{
	return w > 0 ? "forward" : (w < 0 ? "backward" : "planar");
}

int api_modal_lateral_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
			  api_error *err)
{
	const api_model *model = ctx->model;
	const eng_control *ctl = ctx->ctl;
	eng_lateral_params lp;
	eng_modal_result *r = NULL;
	int *wh = NULL, rc = -1, oom = 0, st;
	json_t *res = NULL, *modes = NULL;
	*result = NULL;
	lateral_params_from(canon, model, &lp);
	st = eng_modal_lateral(&model->m, &lp, ctl, &r, &wh);
	if (st != ENG_OK) {
		lateral_engine_error(k, st, "params.wob", err);
		goto out;
	}
	if (!(modes = json_array()))
		goto oom;
	for (int i = 0; i < r->nmodes; i++) {
		const eng_mode *m = &r->modes[i];
		json_t *shape = json_pack("{s:o,s:o}", "at_m", api_json_doubles(m->at_m, m->npoints, 1.0),
					  "value", api_json_doubles(m->value, m->npoints, 1.0));
		json_t *row = json_pack("{s:i,s:f,s:f,s:f,s:s,s:o}", "index", m->index, "frequency_hz",
					m->frequency_hz, "modal_mass", m->modal_mass, "modal_stiffness",
					m->modal_stiffness, "whirl", whirl_name(wh[i]), "shape", shape);
		if (!row || json_array_append_new(modes, row) != 0)
			goto oom;
	}
	res =
	    json_pack("{s:s,s:o,s:i,s:f,s:b}", "field", "lateral", "modes", modes, "count_below_max",
		      r->count_below_max, "max_frequency_hz", r->max_frequency_hz, "truncated", r->truncated);
	modes = NULL;
	if (!res)
		goto oom;
	json_t *units = json_pack("{s:s,s:s,s:s,s:s,s:s}", "frequency_hz", "Hz", "modal_mass", "kg",
				  "modal_stiffness", "N/m", "shape.at_m", "m", "shape.value",
				  "m (lateral displacement), normalised to max |value| = 1");
	if (!units || json_object_set_new(res, "units", units) != 0)
		goto oom;
	json_t *ign = ignored_parts(&model->m, 0, &oom);
	if (!ign || oom || json_object_set_new(res, "ignored", ign) != 0)
		goto oom;
	*result = res;
	res = NULL;
	rc = 0;
	goto out;
oom:
	rc = oom_error(k, err);
out:
	json_decref(modes);
	json_decref(res);
	eng_modal_result_free(r);
	free(wh);
	return rc;
}

int api_modal_lateral_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err)
{
	return api_modal_csv(k, result, b, err); /* with its whirl column */
}

/* Model of the work (seconds, one core), constants in the block at the top: per mode and
 * whirl direction a Wittrick-Williams bracketing and refinement over the chain (a fixed part
 * and a part linear in the nodes), plus the shape recovery (a chain with the sample points as
 * nodes). */
double api_modal_lateral_cost(const api_kind *k, const api_model *model, const json_t *canon)
{
	int dist = strcmp(json_string_value(json_object_get(canon, "axial_load")), "distributed") == 0;
	double nodes = model_nodes(model, dist);
	double modes = (double)json_integer_value(json_object_get(canon, "modes"));
	double points = (double)json_integer_value(json_object_get(canon, "shape_points"));
	double dirs = json_number_value(json_object_get(canon, "rpm")) != 0 ? 2.0 : 1.0;
	(void)k;
	return LAT_COST_JOB + dirs * modes * (LAT_COST_MODE + nodes * LAT_COST_MODE_NODE) +
	       modes * (nodes + points) * LAT_COST_SHAPE_NODE;
}

/* ---- campbell.lateral -------------------------------------------------------------------- */

int api_campbell_lateral_normalise(const api_kind *k, const api_model *model, const json_t *params,
				   json_t **canon, api_error *err)
{
	static const char *const keys[] = {"sweep", "from", "to",	  "points",	  "modes",
					   "rpm",   "wob",  "axial_load", "shape_points", NULL};
	static const char *const sweeps[] = {"rpm", "wob", NULL};
	api_path p;
	int sweep, points, modes, al, spts;
	double from, to, rpm, wob;
	*canon = NULL;
	api_path_init(&p, "params");
	if (!params) {
		api_error_set(err, 422, "invalid_value", "params",
			      "params is required: sweep (\"rpm\" or \"wob\"), from and to");
		return -1;
	}
	if (api_check_object(params, keys, &p, err) != 0)
		return -1;
	if (!json_object_get(params, "sweep") || !json_object_get(params, "from") ||
	    !json_object_get(params, "to")) {
		const char *miss = !json_object_get(params, "sweep")  ? "sweep"
				   : !json_object_get(params, "from") ? "from"
								      : "to";
		size_t old = api_path_key(&p, miss);
		api_error_set(err, 422, "invalid_value", p.s, "%s is required", p.s);
		api_path_pop(&p, old);
		return -1;
	}
	if (get_enum(params, "sweep", sweeps, 0, &p, &sweep, err) != 0 ||
	    api_get_int(params, "points", 21, 2, LAT_MAX_SWEEP_POINTS, &p, &points, err) != 0 ||
	    api_get_int(params, "modes", 6, 1, LAT_MAX_CAMPBELL_MODES, &p, &modes, err) != 0 ||
	    api_get_int(params, "shape_points", LAT_DEFAULT_CAMPBELL_SHAPE, 5, LAT_MAX_CAMPBELL_SHAPE, &p,
			&spts, err) != 0 ||
	    get_rpm(params, "rpm", 0, &p, &rpm, err) != 0 ||
	    api_get_quantity(params, "wob", API_DIM_FORCE, API_P_HI_INVALID, -LAT_MAX_FORCE_N,
			     LAT_MAX_FORCE_N, 0, &p, &wob, NULL, err) != 0 ||
	    get_enum(params, "axial_load", AXIAL_LOADS, 0, &p, &al, err) != 0)
		return -1;
	if (sweep == 0) {
		if (get_rpm(params, "from", 0, &p, &from, err) != 0 ||
		    get_rpm(params, "to", 0, &p, &to, err) != 0)
			return -1;
	} else if (api_get_quantity(params, "from", API_DIM_FORCE, API_P_HI_INVALID, -LAT_MAX_FORCE_N,
				    LAT_MAX_FORCE_N, 0, &p, &from, NULL, err) != 0 ||
		   api_get_quantity(params, "to", API_DIM_FORCE, API_P_HI_INVALID, -LAT_MAX_FORCE_N,
				    LAT_MAX_FORCE_N, 0, &p, &to, NULL, err) != 0) {
		return -1;
	}
	if (check_curvature(k, model, err) != 0)
		return -1;
	if (model->m.curvature.present && (sweep == 0 ? (from != 0 || to != 0) : rpm != 0)) {
		api_error_set(err, 422, "invalid_value", "model.curvature",
			      "%s: the curved BHA is analysed in its plane without rotation (thesis "
			      "sec. 4.2.7 c): sweep the WOB at 0 rpm, or drop model.curvature",
			      k->name);
		return -1;
	}
	*canon = json_pack("{s:s,s:f,s:f,s:i,s:i,s:f,s:f,s:s,s:i}", "sweep", sweeps[sweep], "from", from,
			   "to", to, "points", points, "modes", modes, "rpm", rpm, "wob", wob, "axial_load",
			   AXIAL_LOADS[al], "shape_points", spts);
	if (!*canon) {
		api_error_set(err, 500, "out_of_memory", "params", "out of memory reading params");
		return -1;
	}
	return 0;
}

int api_campbell_lateral_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
			     api_error *err)
{
	const api_model *model = ctx->model;
	const eng_control *ctl = ctx->ctl;
	int rpm_sweep = strcmp(json_string_value(json_object_get(canon, "sweep")), "rpm") == 0;
	int n = (int)json_integer_value(json_object_get(canon, "points"));
	double from = json_number_value(json_object_get(canon, "from"));
	double to = json_number_value(json_object_get(canon, "to"));
	eng_lateral_params lp = {0};
	eng_campbell *c = NULL;
	json_t *res = NULL, *curves = NULL;
	int rc = -1, oom = 0;
	double *vals = api_malloc(sizeof(double) * (size_t)n);
	*result = NULL;
	if (!vals)
		goto oom;
	for (int i = 0; i < n; i++)
		vals[i] = from + (to - from) * i / (n - 1);
	lp.modes = (int)json_integer_value(json_object_get(canon, "modes"));
	lp.shape_points = (int)json_integer_value(json_object_get(canon, "shape_points"));
	lp.rpm = json_number_value(json_object_get(canon, "rpm"));
	lp.wob = json_number_value(json_object_get(canon, "wob"));
	lp.axial_load = strcmp(json_string_value(json_object_get(canon, "axial_load")), "distributed") == 0
			    ? ENG_LOAD_DISTRIBUTED
			    : ENG_LOAD_UNIFORM;
	lp.use_curvature = model->m.curvature.present;
	int st =
	    eng_campbell_lateral(&model->m, &lp, rpm_sweep ? ENG_SWEEP_RPM : ENG_SWEEP_WOB, vals, n, ctl, &c);
	if (st != ENG_OK) {
		lateral_engine_error(k, st, rpm_sweep ? "params.wob" : "params.to", err);
		goto out;
	}
	if (!(curves = json_array()))
		goto oom;
	for (int i = 0; i < c->ncurves; i++) {
		const eng_campbell_curve *cv = &c->curves[i];
		json_t *row = json_pack("{s:i,s:s,s:o,s:o}", "mode", cv->mode, "whirl",
					rpm_sweep ? whirl_name(cv->whirl) : "planar",
					rpm_sweep ? "rpm" : "wob_n", api_json_doubles(c->sweep, n, 1.0),
					"frequency_hz", api_json_doubles(cv->frequency_hz, n, 1.0));
		if (!row || json_array_append_new(curves, row) != 0)
			goto oom;
	}
	res = json_pack("{s:s,s:o}", "sweep", rpm_sweep ? "rpm" : "wob", "curves", curves);
	curves = NULL;
	if (!res)
		goto oom;
	json_t *units = json_pack("{s:s,s:s,s:s,s:s}", "rpm", "rev/min", "wob_n", "N", "frequency_hz",
				  "Hz (null where the mode is outside the computed modes)", "tracking",
				  "mode-shape correlation (MAC) with frequency continuity");
	if (!units || json_object_set_new(res, "units", units) != 0)
		goto oom;
	json_t *ign = ignored_parts(&model->m, 0, &oom);
	if (!ign || oom || json_object_set_new(res, "ignored", ign) != 0)
		goto oom;
	*result = res;
	res = NULL;
	rc = 0;
	goto out;
oom:
	rc = oom_error(k, err);
out:
	api_free(vals);
	json_decref(curves);
	json_decref(res);
	eng_campbell_free(c);
	return rc;
}

int api_campbell_lateral_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err)
{
	const json_t *curves = json_object_get(result, "curves");
	int rpm = strcmp(json_string_value(json_object_get(result, "sweep"))
			     ? json_string_value(json_object_get(result, "sweep"))
			     : "",
			 "rpm") == 0;
	size_t nc = json_array_size(curves);
	if (!json_is_array(curves) || nc == 0) {
		api_error_set(err, 422, "invalid_value", "curves", "the result has no curves");
		return -1;
	}
	const json_t *xs = json_object_get(json_array_get(curves, 0), rpm ? "rpm" : "wob_n");
	api_buf_printf(b, "%s", rpm ? "rpm" : "wob_n");
	for (size_t i = 0; i < nc; i++) {
		const json_t *cv = json_array_get(curves, i);
		api_buf_printf(b, ",mode_%lld_%s_hz",
			       (long long)json_integer_value(json_object_get(cv, "mode")),
			       json_string_value(json_object_get(cv, "whirl")));
	}
	api_buf_printf(b, "\n");
	for (size_t j = 0; j < json_array_size(xs); j++) {
		api_buf_printf(b, "%.12g", json_number_value(json_array_get(xs, j)));
		for (size_t i = 0; i < nc; i++) {
			const json_t *v =
			    json_array_get(json_object_get(json_array_get(curves, i), "frequency_hz"), j);
			if (json_is_number(v))
				api_buf_printf(b, ",%.12g", json_number_value(v));
			else
				api_buf_printf(b, ",");
		}
		api_buf_printf(b, "\n");
	}
	if (b->failed) {
		api_error_set(err, 500, "engine_error", "", "%s: the table is too large", k->name);
		return -1;
	}
	return 0;
}

/* Each sweep point is a modal.lateral job with both whirl directions for rpm sweeps. */
double api_campbell_lateral_cost(const api_kind *k, const api_model *model, const json_t *canon)
{
	int dist = strcmp(json_string_value(json_object_get(canon, "axial_load")), "distributed") == 0;
	int rpm = strcmp(json_string_value(json_object_get(canon, "sweep")), "rpm") == 0;
	double nodes = model_nodes(model, dist);
	double modes = (double)json_integer_value(json_object_get(canon, "modes"));
	double pts = (double)json_integer_value(json_object_get(canon, "points"));
	double spts = (double)json_integer_value(json_object_get(canon, "shape_points"));
	(void)k;
	double dirs = rpm ? 2.0 : 1.0;
	return LAT_COST_JOB + pts * (dirs * modes * (LAT_COST_MODE + nodes * LAT_COST_MODE_NODE) +
				     modes * (nodes + spts) * LAT_COST_SHAPE_NODE);
}

/* ---- buckling ---------------------------------------------------------------------------- */

int api_buckling_normalise(const api_kind *k, const api_model *model, const json_t *params, json_t **canon,
			   api_error *err)
{
	static const char *const keys[] = {"loads",	      "max_load",     "axial_load",
					   "top_follows_wob", "shape_points", NULL};
	api_path p;
	int loads, points, al;
	double maxl = 0;
	int follows = 0;
	*canon = NULL;
	api_path_init(&p, "params");
	if (params && api_check_object(params, keys, &p, err) != 0)
		return -1;
	if (api_get_int(params, "loads", 4, 1, LAT_MAX_LOADS, &p, &loads, err) != 0 ||
	    api_get_int(params, "shape_points", API_DEFAULT_SHAPE_POINTS, API_MIN_SHAPE_POINTS,
			API_MAX_SHAPE_POINTS, &p, &points, err) != 0 ||
	    get_enum(params, "axial_load", AXIAL_LOADS, 1, &p, &al, err) != 0)
		return -1;
	const json_t *mv = json_object_get(params, "max_load");
	if (mv && !json_is_null(mv) &&
	    api_get_quantity(params, "max_load", API_DIM_FORCE, API_P_HI_INVALID, 1e-6, LAT_MAX_FORCE_N, 0,
			     &p, &maxl, NULL, err) != 0)
		return -1;
	const json_t *fv = json_object_get(params, "top_follows_wob");
	if (fv) {
		size_t old = api_path_key(&p, "top_follows_wob");
		if (!json_is_boolean(fv)) {
			api_error_set(err, 422, "invalid_value", p.s, "%s must be true or false", p.s);
			api_path_pop(&p, old);
			return -1;
		}
		follows = json_is_true(fv);
		api_path_pop(&p, old);
	}
	if (follows && al != 1) {
		size_t old = api_path_key(&p, "axial_load");
		api_error_set(err, 422, "invalid_value", p.s,
			      "%s must be \"distributed\" with top_follows_wob (eq. 4.21: the string's "
			      "weight is the WOB)",
			      p.s);
		api_path_pop(&p, old);
		return -1;
	}
	eng_lateral_bc top = model->m.top.lateral.kind;
	if (follows && top != ENG_LAT_CLAMPED && top != ENG_LAT_FREE && top != ENG_LAT_GUIDED) {
		api_error_set(err, 422, "invalid_value", "model.top.lateral",
			      "%s: top_follows_wob (eq. 4.21) needs a clamped, free or guided top "
			      "(the thesis clamps it); a pinned or spring top is not supported",
			      k->name);
		return -1;
	}
	if ((long)loads * points > API_MAX_SHAPE_VALUES) {
		size_t old = api_path_key(&p, "shape_points");
		api_error_set(err, 422, "limit_exceeded", p.s,
			      "loads x shape_points is %ld; at most %d shape values are returned",
			      (long)loads * points, API_MAX_SHAPE_VALUES);
		api_path_pop(&p, old);
		return -1;
	}
	*canon = json_pack("{s:i,s:o,s:s,s:b,s:i}", "loads", loads, "max_load",
			   maxl > 0 ? json_real(maxl) : json_null(), "axial_load", AXIAL_LOADS[al],
			   "top_follows_wob", follows, "shape_points", points);
	if (!*canon) {
		api_error_set(err, 500, "out_of_memory", "params", "out of memory reading params");
		return -1;
	}
	return 0;
}

int api_buckling_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
		     api_error *err)
{
	const api_model *model = ctx->model;
	const eng_control *ctl = ctx->ctl;
	const json_t *mv = json_object_get(canon, "max_load");
	eng_buckling_params bp = {
	    .loads = (int)json_integer_value(json_object_get(canon, "loads")),
	    .max_load = json_is_number(mv) ? json_number_value(mv) : 0.0,
	    .axial_load = strcmp(json_string_value(json_object_get(canon, "axial_load")), "distributed") == 0
			      ? ENG_LOAD_DISTRIBUTED
			      : ENG_LOAD_UNIFORM,
	    .top_follows_wob = json_is_true(json_object_get(canon, "top_follows_wob")),
	    .shape_points = (int)json_integer_value(json_object_get(canon, "shape_points")),
	};
	eng_buckling_result *r = NULL;
	json_t *res = NULL, *loads = NULL;
	int rc = -1, oom = 0;
	*result = NULL;
	int st = eng_buckling(&model->m, &bp, ctl, &r);
	if (st != ENG_OK) {
		api_error_engine(err, st, k->name);
		goto out;
	}
	if (!(loads = json_array()))
		goto oom;
	for (int i = 0; i < r->nloads; i++) {
		const eng_buckling_mode *b = &r->loads[i];
		json_t *shape = json_pack("{s:o,s:o}", "at_m", api_json_doubles(b->at_m, b->npoints, 1.0),
					  "value", api_json_doubles(b->value, b->npoints, 1.0));
		json_t *row = json_pack("{s:i,s:f,s:f,s:o}", "index", b->index, "load_n", b->load_n,
					"top_length_m", b->top_length_m, "shape", shape);
		if (!row || json_array_append_new(loads, row) != 0)
			goto oom;
	}
	res = json_pack("{s:o,s:i}", "critical_loads", loads, "count_below_max", r->count_below_max);
	loads = NULL;
	if (!res)
		goto oom;
	json_t *units =
	    json_pack("{s:s,s:s,s:s,s:s}", "load_n", "N (WOB: compression at the bit)", "top_length_m",
		      "m (length of the top section at this load)", "shape.at_m", "m", "shape.value",
		      "m (lateral displacement), normalised to max |value| = 1");
	if (!units || json_object_set_new(res, "units", units) != 0)
		goto oom;
	json_t *ign = ignored_parts(&model->m, 1, &oom);
	if (!ign || oom || json_object_set_new(res, "ignored", ign) != 0)
		goto oom;
	*result = res;
	res = NULL;
	rc = 0;
	goto out;
oom:
	rc = oom_error(k, err);
out:
	json_decref(loads);
	json_decref(res);
	eng_buckling_result_free(r);
	return rc;
}

int api_buckling_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err)
{
	const json_t *loads = json_object_get(result, "critical_loads");
	size_t i;
	json_t *m;
	if (!json_is_array(loads)) {
		api_error_set(err, 422, "invalid_value", "critical_loads", "the result has no loads");
		return -1;
	}
	api_buf_printf(b, "index,load_n,top_length_m\n");
	json_array_foreach(loads, i, m)
	{
		api_buf_printf(b, "%lld,%.12g,%.12g\n",
			       (long long)json_integer_value(json_object_get(m, "index")),
			       json_number_value(json_object_get(m, "load_n")),
			       json_number_value(json_object_get(m, "top_length_m")));
	}
	if (b->failed) {
		api_error_set(err, 500, "engine_error", "", "%s: the table is too large", k->name);
		return -1;
	}
	return 0;
}

/* Fixed geometry: a WW root search per load, as a mode. eq. 4.21: a bisection of the count
 * (about 50 counts per load, each rebuilding the chain): measured no dearer (47 ms against
 * 33 ms for 4 loads of the Table 4.1 BHA under its weight). Shapes: a chain with the sample
 * points. */
double api_buckling_cost(const api_kind *k, const api_model *model, const json_t *canon)
{
	int dist = strcmp(json_string_value(json_object_get(canon, "axial_load")), "distributed") == 0;
	double nodes = model_nodes(model, dist);
	double loads = (double)json_integer_value(json_object_get(canon, "loads"));
	double pts = (double)json_integer_value(json_object_get(canon, "shape_points"));
	(void)k;
	return LAT_COST_JOB + loads * (LAT_COST_MODE + nodes * LAT_COST_MODE_NODE) +
	       loads * (nodes + pts) * LAT_COST_SHAPE_NODE;
}
