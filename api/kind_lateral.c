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

#include "kind_critical.h"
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

_Static_assert(sizeof(eng_axial_load) == sizeof(int), "an ENUM row writes an int");

/* Rows in the order the checks run (the first error found is the one reported). */
const api_param api_modal_lateral_params[] = {
    {"modes", API_P_INT, API_DIM_NONE, 0, 1, API_MAX_MODES, API_DEFAULT_MODES, NULL, NULL,
     API_P_AT(eng_lateral_params, modes),
     "how many natural frequencies, lowest first (forward and backward whirl counted separately when "
     "rotating)"},
    {"shape_points", API_P_INT, API_DIM_NONE, 0, API_MIN_SHAPE_POINTS, API_MAX_SHAPE_POINTS,
     API_DEFAULT_SHAPE_POINTS, NULL, NULL, API_P_AT(eng_lateral_params, shape_points),
     "samples of each mode shape along the BHA"},
    {"rpm", API_P_QUANTITY, API_DIM_FREQUENCY, API_P_RPM | API_P_HI_INVALID, 0, LAT_MAX_RPM, 0, NULL, NULL,
     API_P_AT(eng_lateral_params, rpm),
     "rotation speed: rev/min, or a frequency (\"2 Hz\"); > 0 gives forward and backward whirl "
     "(gyroscopic terms)"},
    {"wob", API_P_QUANTITY, API_DIM_FORCE, API_P_HI_INVALID, -LAT_MAX_FORCE_N, LAT_MAX_FORCE_N, 0, NULL, NULL,
     API_P_AT(eng_lateral_params, wob), "weight on bit: axial compression at the bit"},
    {"axial_load", API_P_ENUM, API_DIM_NONE, 0, 0, 0, ENG_LOAD_UNIFORM, AXIAL_LOADS, NULL,
     API_P_AT(eng_lateral_params, axial_load),
     "uniform (default, as the thesis' Tables 4.2-4.3): the WOB all along; distributed: relieved "
     "upward by the buoyed weight of the string below (buckling's default); a buckled string is "
     "refused naming the load and the buckling kind's load for it"},
    {"max_frequency", API_P_QUANTITY, API_DIM_FREQUENCY, API_P_NULL_DEFAULT | API_P_HI_INVALID, 1e-6,
     LAT_MAX_FREQUENCY_HZ, 0, NULL, NULL, API_P_AT(eng_lateral_params, max_frequency),
     "upper end of the band; null: the first `modes`"},
    API_PARAM_END};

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

static const char *const SWEEPS[] = {"rpm", "wob", NULL};

/* campbell.lateral: from and to are rotation speeds (rpm sweep) or forces (wob sweep), so
 * there are two tables, equal but for those two rows; the rpm one is the kind's (its
 * schema). Rows in the order the checks run. */
/* clang-format off */
#define CAMPBELL_ROWS(from_to_rows)                                                                     \
	{"sweep", API_P_ENUM, API_DIM_NONE, API_P_REQUIRED, 0, 0, 0, SWEEPS, NULL, API_P_NOWHERE,        \
	 "what varies along the diagram"},                                                               \
	{"points", API_P_INT, API_DIM_NONE, 0, 2, LAT_MAX_SWEEP_POINTS, 21, NULL, NULL, API_P_NOWHERE,   \
	 "points of the sweep, from to to"},                                                             \
	{"modes", API_P_INT, API_DIM_NONE, 0, 1, LAT_MAX_CAMPBELL_MODES, 6, NULL, NULL,                  \
	 API_P_AT(eng_lateral_params, modes),                                                            \
	 "frequencies per point (forward and backward counted separately)"},                             \
	{"shape_points", API_P_INT, API_DIM_NONE, 0, 5, LAT_MAX_CAMPBELL_SHAPE,                          \
	 LAT_DEFAULT_CAMPBELL_SHAPE, NULL, NULL, API_P_AT(eng_lateral_params, shape_points),             \
	 "mode-shape samples used to track the modes (MAC)"},                                            \
	{"rpm", API_P_QUANTITY, API_DIM_FREQUENCY, API_P_RPM | API_P_HI_INVALID, 0, LAT_MAX_RPM, 0,      \
	 NULL, NULL, API_P_AT(eng_lateral_params, rpm), "fixed rpm of a WOB sweep"},                     \
	{"wob", API_P_QUANTITY, API_DIM_FORCE, API_P_HI_INVALID, -LAT_MAX_FORCE_N, LAT_MAX_FORCE_N, 0,   \
	 NULL, NULL, API_P_AT(eng_lateral_params, wob), "fixed WOB of an rpm sweep"},                    \
	{"axial_load", API_P_ENUM, API_DIM_NONE, 0, 0, 0, ENG_LOAD_UNIFORM, AXIAL_LOADS, NULL,           \
	 API_P_AT(eng_lateral_params, axial_load),                                                       \
	 "uniform (default, as modal.lateral and the thesis) or distributed (see modal.lateral)"},      \
	API_CRIT_ORDERS_ROW,                                                                             \
	{"margin", API_P_NUMBER, API_DIM_NONE, API_P_HI_INVALID, 0, 0.5, 0.1, NULL, NULL, API_P_NOWHERE, \
	 "rpm sweep: half-width of a band to avoid around a critical speed, as a fraction of it"},       \
	from_to_rows, API_PARAM_END

#define CAMPBELL_FROM_TO(dim, flags, lo, hi)                                                            \
	{"from", API_P_QUANTITY, dim, (flags) | API_P_REQUIRED, lo, hi, 0, NULL, NULL, API_P_NOWHERE,    \
	 "first value (rpm sweep: rev/min or a frequency; wob sweep: N or a force)"},                    \
	{"to", API_P_QUANTITY, dim, (flags) | API_P_REQUIRED, lo, hi, 0, NULL, NULL, API_P_NOWHERE,      \
	 "last value"}

const api_param api_campbell_lateral_params[] = {
	CAMPBELL_ROWS(CAMPBELL_FROM_TO(API_DIM_FREQUENCY, API_P_RPM | API_P_HI_INVALID, 0, LAT_MAX_RPM))};
static const api_param campbell_wob_params[] = {
	CAMPBELL_ROWS(CAMPBELL_FROM_TO(API_DIM_FORCE, API_P_HI_INVALID, -LAT_MAX_FORCE_N, LAT_MAX_FORCE_N))};
/* clang-format on */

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

/* Rows in the order the checks run (the first error found is the one reported). */
const api_param api_buckling_params[] = {
    {"loads", API_P_INT, API_DIM_NONE, 0, 1, LAT_MAX_LOADS, 4, NULL, NULL,
     API_P_AT(eng_buckling_params, loads), "how many critical loads (WOB at the bit), lowest first"},
    {"shape_points", API_P_INT, API_DIM_NONE, 0, API_MIN_SHAPE_POINTS, API_MAX_SHAPE_POINTS,
     API_DEFAULT_SHAPE_POINTS, NULL, NULL, API_P_AT(eng_buckling_params, shape_points),
     "samples of each buckling shape along the BHA"},
    {"axial_load", API_P_ENUM, API_DIM_NONE, 0, 0, 0, ENG_LOAD_DISTRIBUTED, AXIAL_LOADS, NULL,
     API_P_AT(eng_buckling_params, axial_load),
     "distributed: the compression is relieved upward by the buoyed weight of the string below "
     "(sec. 4.3.1)"},
    {"max_load", API_P_QUANTITY, API_DIM_FORCE, API_P_NULL_DEFAULT | API_P_HI_INVALID, 1e-6, LAT_MAX_FORCE_N,
     0, NULL, NULL, API_P_AT(eng_buckling_params, max_load),
     "upper end of the searched loads; null: the first `loads`"},
    {"top_follows_wob", API_P_BOOL, API_DIM_NONE, 0, 0, 0, 0, NULL, NULL,
     API_P_AT(eng_buckling_params, top_follows_wob),
     "eq. 4.21: the first (top) section is as long as makes the string's buoyed weight equal the WOB; "
     "components keep their distance from the bit"},
    API_PARAM_END};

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

/* The end of a CSV table: 0, or -1 (an error) when the buffer hit its cap on the way. */
static int csv_done(const api_kind *k, const api_buf *b, api_error *err)
{
	if (!b->failed)
		return 0;
	api_error_set(err, 500, "engine_error", "", "%s: the table is too large", k->name);
	return -1;
}

/* {"at_m": [...], "value": [...]}: a mode or buckling shape of n points; NULL out of memory. */
static json_t *shape_json(const double *at_m, const double *value, int n)
{
	return json_pack("{s:o,s:o}", "at_m", api_json_doubles(at_m, (size_t)n, 1.0), "value",
			 api_json_doubles(value, (size_t)n, 1.0));
}

/* The end of every lateral result: res gets units (stolen, may be NULL: out of memory) and the
 * model parts the kind ignored (ignored_parts), then moves to *result. 0, or -1 out of memory
 * (res is then still the caller's, *result untouched). */
static int lateral_result(json_t *res, json_t *units, const eng_model *m, int buckling, json_t **result)
{
	int oom = 0;
	if (!units || json_object_set_new(res, "units", units) != 0)
		return -1;
	json_t *ign = ignored_parts(m, buckling, &oom);
	if (oom) {
		json_decref(ign);
		return -1;
	}
	if (!ign || json_object_set_new(res, "ignored", ign) != 0)
		return -1;
	*result = res;
	return 0;
}

/* Engine status to a message a drilling engineer can act on; wob_path names the parameter
 * that set the compression (params.wob, or params.to of a WOB sweep). */
static void lateral_engine_error(const api_kind *k, int st, const char *wob_path, int axial_load, api_error *err)
{
	if (st == ENG_EUNSUPPORTED)
		api_error_set(err, 422, "invalid_value", wob_path,
			      "%s: the BHA is buckled under this WOB (its static lateral stiffness "
			      "is not positive): lower %s below the first critical load, which the "
			      "buckling kind finds with the same axial_load (\"%s\")",
			      k->name, wob_path, axial_load ? "distributed" : "uniform");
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
	api_path p;
	eng_lateral_params lp;
	int rc = -1;
	memset(&lp, 0, sizeof lp);
	api_path_init(&p, "params");
	if (api_params_read(k->params, params, &p, canon, &lp, err) != 0)
		goto out;
	if ((long)lp.modes * lp.shape_points > API_MAX_SHAPE_VALUES) {
		size_t old = api_path_key(&p, "shape_points");
		api_error_set(err, 422, "limit_exceeded", p.s,
			      "modes x shape_points is %ld; at most %d shape values are returned "
			      "(lower shape_points)",
			      (long)lp.modes * lp.shape_points, API_MAX_SHAPE_VALUES);
		api_path_pop(&p, old);
		goto out;
	}
	if (check_curvature(k, model, err) != 0)
		goto out;
	if (model->m.curvature.present && lp.rpm != 0) {
		size_t old = api_path_key(&p, "rpm");
		api_error_set(err, 422, "invalid_value", p.s,
			      "%s: the curved BHA (model.curvature) is analysed in its plane without "
			      "rotation (thesis sec. 4.2.7 c): set params.rpm to 0 or drop the curvature",
			      k->name);
		api_path_pop(&p, old);
		goto out;
	}
	rc = 0;
out:
	if (rc != 0) {
		json_decref(*canon);
		*canon = NULL;
	}
	return rc;
}

static void lateral_params_from(const json_t *canon, const api_model *model, eng_lateral_params *lp)
{
	memset(lp, 0, sizeof *lp);
	api_params_copy(api_modal_lateral_params, canon, lp);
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
	int *wh = NULL, rc = -1, st;
	json_t *res = NULL, *modes = NULL;
	*result = NULL;
	lateral_params_from(canon, model, &lp);
	st = eng_modal_lateral(&model->m, &lp, ctl, &r, &wh);
	if (st != ENG_OK) {
		lateral_engine_error(k, st, "params.wob", lp.axial_load, err);
		goto out;
	}
	if (!(modes = json_array()))
		goto oom;
	for (int i = 0; i < r->nmodes; i++) {
		const eng_mode *m = &r->modes[i];
		json_t *shape = shape_json(m->at_m, m->value, m->npoints);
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
	if (lateral_result(res, units, &model->m, 0, result) != 0)
		goto oom;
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
	/* bench/bench_cost.c: the shared per-mode terms ran 2.9 to 5.8x low for modal.lateral
	 * (its root search refines each mode further than campbell's sweep does) */
	return 4.0 * (LAT_COST_JOB + dirs * modes * (LAT_COST_MODE + nodes * LAT_COST_MODE_NODE) +
		      modes * (nodes + points) * LAT_COST_SHAPE_NODE);
}

/* ---- campbell.lateral -------------------------------------------------------------------- */

int api_campbell_lateral_normalise(const api_kind *k, const api_model *model, const json_t *params,
				   json_t **canon, api_error *err)
{
	api_path p;
	eng_lateral_params lp;
	int sweep = 0, rc = -1;
	double from = 0, to = 0;
	memset(&lp, 0, sizeof lp);
	*canon = NULL;
	api_path_init(&p, "params");
	if (!params) {
		api_error_set(err, 422, "invalid_value", "params",
			      "params is required: sweep (\"rpm\" or \"wob\"), from and to");
		goto out;
	}
	if (api_params_check_keys(k->params, params, &p, err) != 0)
		goto out;
	/* sweep, from and to are required (REQUIRED rows, for the schema); their absence is
	 * refused here as "invalid_value" (the code clients know), before any value is read */
	const char *miss = !json_object_get(params, "sweep")  ? "sweep"
			   : !json_object_get(params, "from") ? "from"
			   : !json_object_get(params, "to")   ? "to"
							      : NULL;
	if (miss) {
		size_t old = api_path_key(&p, miss);
		api_error_set(err, 422, "invalid_value", p.s, "%s is required", p.s);
		api_path_pop(&p, old);
		goto out;
	}
	if (api_param_enum(params, &k->params[0], &p, &sweep, NULL, err) != 0 ||
	    api_params_read(sweep == 0 ? k->params : campbell_wob_params, params, &p, canon, &lp, err) != 0)
		goto out;
	if (sweep == 0 && api_critical_orders_canon(*canon, err) != 0)
		goto out;
	if (sweep != 0 && !json_is_null(json_object_get(*canon, "orders"))) {
		api_error_set(err, 422, "invalid_value", "params.orders",
			      "params.orders: critical speeds come with an rpm sweep; for critical rpm "
			      "against WOB use the critical_speeds kind");
		goto out;
	}
	from = json_number_value(json_object_get(*canon, "from"));
	to = json_number_value(json_object_get(*canon, "to"));
	if (check_curvature(k, model, err) != 0)
		goto out;
	if (model->m.curvature.present && (sweep == 0 ? (from != 0 || to != 0) : lp.rpm != 0)) {
		api_error_set(err, 422, "invalid_value", "model.curvature",
			      "%s: the curved BHA is analysed in its plane without rotation (thesis "
			      "sec. 4.2.7 c): sweep the WOB at 0 rpm, or drop model.curvature",
			      k->name);
		goto out;
	}
	rc = 0;
out:
	if (rc != 0) {
		json_decref(*canon);
		*canon = NULL;
	}
	return rc;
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
	int rc = -1;
	double *vals = api_malloc(sizeof(double) * (size_t)n);
	*result = NULL;
	if (!vals)
		goto oom;
	for (int i = 0; i < n; i++)
		vals[i] = from + (to - from) * i / (n - 1);
	api_params_copy(k->params, canon, &lp);
	lp.use_curvature = model->m.curvature.present;
	int st =
	    eng_campbell_lateral(&model->m, &lp, rpm_sweep ? ENG_SWEEP_RPM : ENG_SWEEP_WOB, vals, n, ctl, &c);
	if (st != ENG_OK) {
		lateral_engine_error(k, st, rpm_sweep ? "params.wob" : "params.to", lp.axial_load, err);
		goto out;
	}
	if (!(curves = json_array()))
		goto oom;
	for (int i = 0; i < c->ncurves; i++) {
		const eng_campbell_curve *cv = &c->curves[i];
		json_t *row = json_pack("{s:i,s:s,s:o,s:o}", "mode", cv->mode, "whirl",
					whirl_name(cv->whirl),
					rpm_sweep ? "rpm" : "wob_n", api_json_doubles(c->sweep, n, 1.0),
					"frequency_hz", api_json_doubles(cv->frequency_hz, n, 1.0));
		if (!row || json_array_append_new(curves, row) != 0)
			goto oom;
	}
	res = json_pack("{s:s,s:o}", "sweep", rpm_sweep ? "rpm" : "wob", "curves", curves);
	curves = NULL;
	if (!res)
		goto oom;
	if (rpm_sweep) { /* the critical speeds at params.wob (kind_critical.c, shared) */
		int orders[API_CRIT_MAX_ORDERS], no = api_critical_orders(canon, orders);
		if (api_critical_wob_json(k->name, model, lp.wob, lp.axial_load, fmin(from, to), fmax(from, to), n,
					  orders, no, json_number_value(json_object_get(canon, "margin")), ctl, res,
					  NULL, err) != 0)
			goto out;
	}
	json_t *units = json_pack("{s:s,s:s,s:s,s:s}", "rpm", "rev/min", "wob_n", "N", "frequency_hz",
				  "Hz (null where the mode is outside the computed modes)", "tracking",
				  "mode-shape correlation (MAC) with frequency continuity");
	if (lateral_result(res, units, &model->m, 0, result) != 0)
		goto oom;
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
	return csv_done(k, b, err);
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
	/* an rpm sweep carries the critical speeds of its orders (kind_critical.c) */
	double crit = rpm ? api_critical_cost_wob(model, dist, (int)pts,
						  (int)json_array_size(json_object_get(canon, "orders")))
			  : 0.0;
	return LAT_COST_JOB + crit +
	       pts * (dirs * modes * (LAT_COST_MODE + nodes * LAT_COST_MODE_NODE) +
		      modes * (nodes + spts) * LAT_COST_SHAPE_NODE);
}

/* ---- buckling ---------------------------------------------------------------------------- */

int api_buckling_normalise(const api_kind *k, const api_model *model, const json_t *params, json_t **canon,
			   api_error *err)
{
	api_path p;
	eng_buckling_params bp;
	int rc = -1;
	memset(&bp, 0, sizeof bp);
	api_path_init(&p, "params");
	if (api_params_read(k->params, params, &p, canon, &bp, err) != 0)
		goto out;
	if (bp.top_follows_wob && bp.axial_load != ENG_LOAD_DISTRIBUTED) {
		size_t old = api_path_key(&p, "axial_load");
		api_error_set(err, 422, "invalid_value", p.s,
			      "%s must be \"distributed\" with top_follows_wob (eq. 4.21: the string's "
			      "weight is the WOB)",
			      p.s);
		api_path_pop(&p, old);
		goto out;
	}
	eng_lateral_bc top = model->m.top.lateral.kind;
	if (bp.top_follows_wob && top != ENG_LAT_CLAMPED && top != ENG_LAT_FREE && top != ENG_LAT_GUIDED) {
		api_error_set(err, 422, "invalid_value", "model.top.lateral",
			      "%s: top_follows_wob (eq. 4.21) needs a clamped, free or guided top "
			      "(the thesis clamps it); a pinned or spring top is not supported",
			      k->name);
		goto out;
	}
	if ((long)bp.loads * bp.shape_points > API_MAX_SHAPE_VALUES) {
		size_t old = api_path_key(&p, "shape_points");
		api_error_set(err, 422, "limit_exceeded", p.s,
			      "loads x shape_points is %ld; at most %d shape values are returned",
			      (long)bp.loads * bp.shape_points, API_MAX_SHAPE_VALUES);
		api_path_pop(&p, old);
		goto out;
	}
	rc = 0;
out:
	if (rc != 0) {
		json_decref(*canon);
		*canon = NULL;
	}
	return rc;
}

int api_buckling_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
		     api_error *err)
{
	const api_model *model = ctx->model;
	const eng_control *ctl = ctx->ctl;
	eng_buckling_params bp;
	memset(&bp, 0, sizeof bp);
	api_params_copy(k->params, canon, &bp);
	eng_buckling_result *r = NULL;
	json_t *res = NULL, *loads = NULL;
	int rc = -1;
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
		json_t *shape = shape_json(b->at_m, b->value, b->npoints);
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
	if (lateral_result(res, units, &model->m, 1, result) != 0)
		goto oom;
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
	return csv_done(k, b, err);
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
	/* bench/bench_cost.c: the shared per-mode terms ran 3.5 to 7.1x low for buckling (each
	 * load is a search over the axial load, many eigen-solves) */
	return 5.0 * (LAT_COST_JOB + loads * (LAT_COST_MODE + nodes * LAT_COST_MODE_NODE) +
		      loads * (nodes + pts) * LAT_COST_SHAPE_NODE);
}
