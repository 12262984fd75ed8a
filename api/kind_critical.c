/* api/kind_critical.c: the critical_speeds kind (issue 16, docs/API-results.md 1): for each
 * WOB the Campbell curves, the critical rpm of every mode x excitation order crossing
 * (engine/critical.h, exact by the Wittrick-Williams count), bands to avoid and safe windows.
 *
 * What it uses of the model: as modal.lateral (kind_lateral.c's file comment); curvature is
 * refused (the curved element is in-plane and does not rotate, sec. 4.2.7 c). Parameters: an
 * rpm range (bare numbers rev/min), WOBs as a force, a list or a range, excitation orders
 * (1: mass imbalance; n: an n-blade bit; 3: a roller cone's axial excitation), a margin
 * (fraction of the critical rpm) and the axial load model, "distributed" by default as in
 * every lateral kind (docs/API-results.md 5). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "critical.h"
#include "kind_critical.h"
#include "kinds.h"
#include "lateral.h"
#include "params.h"
#include "units.h"

/* ---- Limits of the kind (as the lateral kinds' block in kind_lateral.c, with why) ------- */
#define CRIT_MAX_RPM	    3000.0 /* drilling runs at 60-400 rpm; turbines and tests above */
#define CRIT_MAX_FORCE_N    1e8	   /* 10 000 t: beyond any rig */
#define CRIT_MAX_POINTS	    200	   /* rpm samples: a plotted curve needs far fewer */
#define CRIT_MAX_MODES	    40	   /* curves per WOB, as campbell.lateral */
#define CRIT_MAX_SHAPE	    501	   /* MAC samples, as campbell.lateral */
#define CRIT_MAX_MARGIN	    0.5	   /* a band of +-50 % already covers an octave */
#define CRIT_DEFAULT_WOBS_N 5	   /* points of a wob_range without its own */
/* Cost model (seconds, one core), measured Dec 2026 on the 2-core build machine through
 * api_job_run (tests/api/test_critical.c, a 30 m single-section shaft to 500 rpm): one count
 * (chain build and WW count) about 1 ms (a long element at high frequency is split into many
 * pieces), plus 2e-5 s per chain node; a Campbell point as kind_lateral.c. The constants
 * overestimate the measured times by about 2x, a margin for a loaded machine. */
#define CRIT_COST_JOB	    2e-3
#define CRIT_COST_COUNT	    2e-3 /* per count */
#define CRIT_COST_NODE	    8e-5 /* per chain node and count */
#define CRIT_COST_MODE	    2e-3 /* per Campbell mode and direction */
#define CRIT_BISECTIONS	    20.0 /* counts per crossing: CRIT_RTOL over a sample step */
/* relative tolerance of a critical rpm: 3e-4 rpm at 300 rpm, far below what a BHA model
 * knows of itself (its frequencies are good to 1e-3 at best); each halving costs a count */
#define CRIT_RTOL	    1e-6
#define CRIT_CROSSINGS	    6.0	 /* crossings per order and direction assumed by the cost */
/* ----------------------------------------------------------------------------------------- */

static const char *const AXIAL_LOADS[] = {"uniform", "distributed", NULL};

/* The item rows of the lists (API_P_LIST: params.h). */
const api_param api_critical_order_item[] = {
    {"", API_P_INT, API_DIM_NONE, 0, 1, API_CRIT_MAX_ORDER, 1, NULL, NULL, API_P_NOWHERE,
     "n: the excitation at n x the rotation speed"},
    API_PARAM_END};
static const api_param wob_item[] = {
    {"", API_P_QUANTITY, API_DIM_FORCE, API_P_HI_INVALID, -CRIT_MAX_FORCE_N, CRIT_MAX_FORCE_N, 0, NULL, NULL,
     API_P_NOWHERE, "a weight on bit (compression at the bit)"},
    API_PARAM_END};
static const api_param wob_range_rows[] = {
    {"from", API_P_QUANTITY, API_DIM_FORCE, API_P_REQUIRED | API_P_HI_INVALID, -CRIT_MAX_FORCE_N,
     CRIT_MAX_FORCE_N, 0, NULL, NULL, API_P_NOWHERE, "lowest WOB"},
    {"to", API_P_QUANTITY, API_DIM_FORCE, API_P_REQUIRED | API_P_HI_INVALID, -CRIT_MAX_FORCE_N,
     CRIT_MAX_FORCE_N, 0, NULL, NULL, API_P_NOWHERE, "highest WOB"},
    {"points", API_P_INT, API_DIM_NONE, 0, 2, API_CRIT_MAX_WOBS, CRIT_DEFAULT_WOBS_N, NULL, NULL,
     API_P_NOWHERE, "equally spaced WOBs from from to to"},
    API_PARAM_END};

/* Rows in the order the checks run. wob_range is folded into wob by normalise (canonical:
 * the list of WOBs, sorted and unique; wob_range null), orders sorted and unique. */
const api_param api_critical_params[] = {
    {"from", API_P_QUANTITY, API_DIM_FREQUENCY, API_P_RPM | API_P_HI_INVALID, 0, CRIT_MAX_RPM, 0, NULL, NULL,
     API_P_NOWHERE, "lowest rotation speed studied: rev/min, or a frequency (\"2 Hz\")"},
    {"to", API_P_QUANTITY, API_DIM_FREQUENCY, API_P_RPM | API_P_HI_INVALID | API_P_REQUIRED | API_P_LO_OPEN, 0,
     CRIT_MAX_RPM, 0, NULL, NULL, API_P_NOWHERE, "highest rotation speed studied (rev/min)"},
    {"points", API_P_INT, API_DIM_NONE, 0, 2, CRIT_MAX_POINTS, 21, NULL, NULL, API_P_NOWHERE,
     "rpm samples of the curves and of the crossing search"},
    {"wob", API_P_LIST, API_DIM_NONE, API_P_NULL_DEFAULT, 1, API_CRIT_MAX_WOBS, 0, NULL, wob_item,
     API_P_NOWHERE, "the WOBs (compression at the bit) of the map; null: [0] (or wob_range)"},
    {"wob_range", API_P_OBJECT, API_DIM_NONE, API_P_NULL_DEFAULT, 0, 0, 0, NULL, wob_range_rows,
     API_P_NOWHERE, "instead of wob: equally spaced WOBs"},
    API_CRIT_ORDERS_ROW,
    {"margin", API_P_NUMBER, API_DIM_NONE, API_P_HI_INVALID, 0, CRIT_MAX_MARGIN, 0.1, NULL, NULL,
     API_P_NOWHERE, "half-width of a band to avoid, as a fraction of its critical rpm"},
    {"axial_load", API_P_ENUM, API_DIM_NONE, 0, 0, 0, 1, AXIAL_LOADS, NULL, API_P_NOWHERE,
     "distributed (default, as buckling): relieved upward by the buoyed weight of the string "
     "below; uniform: the WOB all along"},
    {"modes", API_P_INT, API_DIM_NONE, 0, 1, CRIT_MAX_MODES, 6, NULL, NULL, API_P_NOWHERE,
     "frequencies per rpm sample in the curves (forward and backward counted separately)"},
    {"shape_points", API_P_INT, API_DIM_NONE, 0, 5, CRIT_MAX_SHAPE, 41, NULL, NULL, API_P_NOWHERE,
     "mode-shape samples used to track the curves (MAC)"},
    API_PARAM_END};

const char api_critical_example[] =
    "{\"kind\":\"critical_speeds\",\"model\":{"
    "\"material\":{\"youngs_modulus\":\"210 GPa\",\"shear_modulus\":\"81 GPa\","
    "\"density\":\"7800 kg/m3\"},"
    "\"sections\":["
    "{\"name\":\"c1\",\"length\":\"23.622 m\",\"outer_diameter\":\"6.75 in\",\"inner_diameter\":\"2.8125 "
    "in\"},"
    "{\"name\":\"c2\",\"length\":\"27.578 m\",\"outer_diameter\":\"8 in\",\"inner_diameter\":\"2.8125 in\"}],"
    "\"components\":[{\"type\":\"stabilizer\",\"at\":\"23.622 m\",\"stiffness\":\"1e6 N/m\"},"
    "{\"type\":\"stabilizer\",\"at\":\"45 m\",\"stiffness\":\"1e6 N/m\"}],"
    "\"top\":{\"lateral\":{\"boundary\":\"clamped\"}},\"bit\":{\"lateral\":\"pinned\"}},"
    "\"params\":{\"from\":0,\"to\":\"250 rpm\",\"points\":9,\"wob\":[\"0 kN\",\"50 kN\"],"
    "\"orders\":[1,3],\"margin\":0.1,\"modes\":4}}";

/* ---- Shared readers ----------------------------------------------------------------- */

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return (x > y) - (x < y);
}

int api_critical_orders(const json_t *canon, int *out)
{
	const json_t *o = json_object_get(canon, "orders");
	int n = 0;
	for (size_t i = 0; i < json_array_size(o) && n < API_CRIT_MAX_ORDERS; i++)
		out[n++] = (int)json_integer_value(json_array_get(o, i));
	return n;
}

/* canon[key], an array of numbers (or null: [def]), sorted and unique in place. 0 or -1. */
static int sort_unique(json_t *canon, const char *key, double def, int integer)
{
	const json_t *a = json_object_get(canon, key);
	double v[API_CRIT_MAX_WOBS > API_CRIT_MAX_ORDERS ? API_CRIT_MAX_WOBS : API_CRIT_MAX_ORDERS];
	size_t n = 0;
	if (json_is_null(a) || !a)
		v[n++] = def;
	for (size_t i = 0; i < json_array_size(a) && n < sizeof v / sizeof v[0]; i++)
		v[n++] = json_number_value(json_array_get(a, i));
	qsort(v, n, sizeof v[0], cmp_double);
	json_t *arr = json_array();
	for (size_t i = 0; arr && i < n; i++)
		if ((i == 0 || v[i] != v[i - 1]) &&
		    json_array_append_new(arr, integer ? json_integer((json_int_t)v[i]) : json_real(v[i])) != 0) {
			json_decref(arr);
			arr = NULL;
		}
	return arr && json_object_set_new(canon, key, arr) == 0 ? 0 : -1;
}

int api_critical_orders_canon(json_t *canon, api_error *err)
{
	if (sort_unique(canon, "orders", 1, 1) != 0) {
		api_error_set(err, 500, "out_of_memory", "params.orders", "out of memory reading params.orders");
		return -1;
	}
	return 0;
}

int api_critical_normalise(const api_kind *k, const api_model *model, const json_t *params, json_t **canon,
			   api_error *err)
{
	api_path p;
	int rc = -1;
	*canon = NULL;
	api_path_init(&p, "params");
	if (api_params_read(k->params, params, &p, canon, NULL, err) != 0)
		goto out;
	double from = json_number_value(json_object_get(*canon, "from"));
	double to = json_number_value(json_object_get(*canon, "to"));
	if (!(to > from)) {
		api_error_set(err, 422, "invalid_value", "params.to",
			      "params.to (%.6g rev/min) must be above params.from (%.6g rev/min)", to, from);
		goto out;
	}
	const json_t *r = json_object_get(*canon, "wob_range");
	if (json_is_object(r)) {
		if (!json_is_null(json_object_get(*canon, "wob"))) {
			api_error_set(err, 422, "invalid_value", "params.wob_range",
				      "give params.wob or params.wob_range, not both");
			goto out;
		}
		double lo = json_number_value(json_object_get(r, "from")), hi = json_number_value(json_object_get(r, "to"));
		int n = (int)json_integer_value(json_object_get(r, "points"));
		if (!(hi > lo)) {
			api_error_set(err, 422, "invalid_value", "params.wob_range.to",
				      "params.wob_range.to (%.6g N) must be above params.wob_range.from (%.6g N)", hi,
				      lo);
			goto out;
		}
		json_t *w = json_array();
		for (int i = 0; w && i < n; i++)
			if (json_array_append_new(w, json_real(api_round_sig(lo + (hi - lo) * i / (n - 1)))) != 0) {
				json_decref(w);
				w = NULL;
			}
		if (!w || json_object_set_new(*canon, "wob", w) != 0 ||
		    json_object_set_new(*canon, "wob_range", json_null()) != 0)
			goto oom;
	}
	if (sort_unique(*canon, "wob", 0, 0) != 0 || api_critical_orders_canon(*canon, err) != 0)
		goto oom;
	if (model->m.curvature.present) {
		api_error_set(err, 422, "invalid_value", "model.curvature",
			      "critical_speeds: the curved BHA is analysed in its plane without rotation "
			      "(thesis sec. 4.2.7 c); drop model.curvature");
		goto out;
	}
	rc = 0;
	goto out;
oom:
	api_error_set(err, 500, "out_of_memory", "params", "out of memory reading params");
out:
	if (rc != 0) {
		json_decref(*canon);
		*canon = NULL;
	}
	return rc;
}

/* ---- Bands ------------------------------------------------------------------------------ */

typedef struct {
	double a, b;
} band;

static int cmp_band(const void *x, const void *y)
{
	const band *u = x, *v = y;
	return (u->a > v->a) - (u->a < v->a);
}

/* Sorts and merges overlapping bands in place: the count left. */
static int merge_bands(band *v, int n)
{
	int m = 0;
	if (n > 1)
		qsort(v, (size_t)n, sizeof *v, cmp_band);
	for (int i = 0; i < n; i++) {
		if (m > 0 && v[i].a <= v[m - 1].b)
			v[m - 1].b = fmax(v[m - 1].b, v[i].b);
		else
			v[m++] = v[i];
	}
	return m;
}

static json_t *window_json(double a, double b)
{
	return json_pack("{s:f,s:f}", "from_rpm", a, "to_rpm", b);
}

/* The safe windows of [from, to] outside the merged bands v[0..n): a JSON array, and the
 * widest (index in *wi, -1 when none) with its width. NULL on memory failure. */
static json_t *safe_json(const band *v, int n, double from, double to, double *widest)
{
	json_t *arr = json_array();
	double x = from;
	*widest = 0;
	for (int i = 0; arr && i <= n; i++) {
		double end = i < n ? v[i].a : to;
		if (end > x) {
			if (json_array_append_new(arr, window_json(x, end)) != 0) {
				json_decref(arr);
				return NULL;
			}
			*widest = fmax(*widest, end - x);
		}
		if (i < n)
			x = fmax(x, v[i].b);
	}
	return arr;
}

static const char *whirl_word(int w)
{
	return w > 0 ? "forward" : (w < 0 ? "backward" : "planar");
}

int api_critical_wob_json(const char *kind, const api_model *model, double wob, int axial_load, double from,
			  double to, int samples, const int *orders, int norders, double margin,
			  const eng_control *ctl, json_t *obj, int *buckled, api_error *err)
{
	eng_critical_params cp = {.rpm_from = from,
				  .rpm_to = to,
				  .samples = samples,
				  .wob = wob,
				  .axial_load = axial_load ? ENG_LOAD_DISTRIBUTED : ENG_LOAD_UNIFORM,
				  .orders = orders,
				  .norders = norders,
				  .rtol = CRIT_RTOL};
	eng_critical_speed *cs = NULL;
	band *bands = NULL;
	json_t *crit = NULL, *avoid = NULL, *safe = NULL;
	int n = 0, bk = 0, rc = -1, bad = 0;
	int st = eng_critical_speeds(&model->m, &cp, ctl, &cs, &n, &bk);
	if (st != ENG_OK) {
		api_error_engine(err, st, kind);
		goto out;
	}
	if (buckled)
		*buckled = bk;
	bands = malloc(sizeof *bands * (size_t)(n + 1));
	if (!bands || !(crit = json_array()) || !(avoid = json_array()))
		goto oom;
	for (int i = 0; i < n; i++) {
		bands[i] = (band){fmax(from, cs[i].rpm * (1 - margin)), fmin(to, cs[i].rpm * (1 + margin))};
		json_t *row = json_pack("{s:i,s:s,s:i,s:f,s:f,s:[f,f]}", "mode", cs[i].mode, "whirl",
					whirl_word(cs[i].whirl), "order", cs[i].order, "rpm", cs[i].rpm,
					"frequency_hz", cs[i].frequency_hz, "band_rpm", bands[i].a, bands[i].b);
		if (!row || json_array_append_new(crit, row) != 0)
			goto oom;
	}
	int nb = n;
	if (bk)
		bands[nb++] = (band){from, to};
	/* the merged bands, each with the crossings inside (critical_speeds is ascending) */
	band *mb = malloc(sizeof *mb * (size_t)(nb ? nb : 1));
	if (!mb)
		goto oom;
	memcpy(mb, bands, sizeof *mb * (size_t)nb);
	int nm = merge_bands(mb, nb);
	for (int j = 0; j < nm && !bad; j++) {
		json_t *idx = json_array(), *row = window_json(mb[j].a, mb[j].b);
		for (int i = 0; idx && i < n; i++)
			if (cs[i].rpm >= mb[j].a && cs[i].rpm <= mb[j].b)
				bad |= json_array_append_new(idx, json_integer(i)) != 0;
		if (!idx || !row || json_object_set_new(row, "critical_speeds", idx) != 0 ||
		    json_array_append_new(avoid, row) != 0)
			bad = 1;
	}
	double widest = 0;
	safe = bad ? NULL : safe_json(mb, nm, from, to, &widest);
	free(mb);
	if (!safe)
		goto oom;
	json_t *wide = json_null();
	for (size_t i = 0; i < json_array_size(safe); i++) {
		const json_t *w = json_array_get(safe, i);
		double width = json_number_value(json_object_get(w, "to_rpm")) -
			       json_number_value(json_object_get(w, "from_rpm"));
		if (width == widest && json_is_null(wide))
			wide = json_deep_copy(w);
	}
	bad |= json_object_set_new(obj, "buckled", json_boolean(bk)) != 0;
	bad |= json_object_set_new(obj, "critical_speeds", crit) != 0;
	crit = NULL;
	bad |= json_object_set_new(obj, "avoid_bands", avoid) != 0;
	avoid = NULL;
	bad |= json_object_set_new(obj, "safe_windows", safe) != 0;
	safe = NULL;
	bad |= json_object_set_new(obj, "first_critical_rpm", n ? json_real(cs[0].rpm) : json_null()) != 0;
	bad |= json_object_set_new(obj, "widest_safe_window", wide) != 0;
	if (bad)
		goto oom;
	rc = 0;
	goto out;
oom:
	api_error_set(err, 500, "engine_error", "", "%s: out of memory building the result", kind);
out:
	free(cs);
	free(bands);
	json_decref(crit);
	json_decref(avoid);
	json_decref(safe);
	return rc;
}

/* ---- The kind --------------------------------------------------------------------------- */

static json_t *curves_json(const eng_campbell *c)
{
	json_t *arr = json_array();
	for (int i = 0; arr && i < c->ncurves; i++) {
		const eng_campbell_curve *cv = &c->curves[i];
		json_t *row = json_pack("{s:i,s:s,s:o,s:o}", "mode", cv->mode, "whirl", whirl_word(cv->whirl),
					"rpm", api_json_doubles(c->sweep, (size_t)c->npoints, 1.0), "frequency_hz",
					api_json_doubles(cv->frequency_hz, (size_t)c->npoints, 1.0));
		if (!row || json_array_append_new(arr, row) != 0) {
			json_decref(arr);
			arr = NULL;
		}
	}
	return arr;
}

/* The model parts the kind does not use, as modal.lateral's list. */
static json_t *ignored_json(const eng_model *m)
{
	json_t *l = json_array();
	int oom = 0;
	if (!l)
		return NULL;
	api_ignore_path(l, api_end1_set(&m->top.axial), "model.top.axial", -1, &oom);
	api_ignore_path(l, api_end1_set(&m->top.torsional), "model.top.torsional", -1, &oom);
	api_ignore_path(l, api_end1_set(&m->bit.axial), "model.bit.axial", -1, &oom);
	api_ignore_path(l, api_end1_set(&m->bit.torsional), "model.bit.torsional", -1, &oom);
	api_ignore_path(l, m->bit.inertia != 0, "model.bit.inertia", -1, &oom);
	api_ignore_path(l, m->damping.model != ENG_DAMP_NONE, "model.damping", -1, &oom);
	for (int i = 0; i < m->ncomponents; i++) {
		const eng_component *c = &m->components[i];
		api_ignore_path(l, c->type == ENG_COMP_SHOCK_SUB, "", i, &oom);
		api_ignore_path(l, c->type == ENG_COMP_STABILIZER && c->damping != 0, ".damping", i, &oom);
		api_ignore_path(l, c->type == ENG_COMP_MASS && c->inertia != 0, ".inertia", i, &oom);
	}
	if (oom) {
		json_decref(l);
		return NULL;
	}
	return l;
}

int api_critical_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
		     api_error *err)
{
	const api_model *model = ctx->model;
	double from = json_number_value(json_object_get(canon, "from"));
	double to = json_number_value(json_object_get(canon, "to"));
	double margin = json_number_value(json_object_get(canon, "margin"));
	int pts = (int)json_integer_value(json_object_get(canon, "points"));
	int dist = strcmp(json_string_value(json_object_get(canon, "axial_load")), "distributed") == 0;
	const json_t *wobs = json_object_get(canon, "wob");
	int orders[API_CRIT_MAX_ORDERS], no = api_critical_orders(canon, orders);
	size_t nw = json_array_size(wobs);
	json_t *res = NULL, *arr = NULL, *w = NULL;
	eng_campbell *c = NULL;
	band *all = NULL;
	int na = 0, rc = -1, bad = 0;
	double first = INFINITY, *rpm = api_malloc(sizeof(double) * (size_t)pts);
	*result = NULL;
	if (!rpm || !(arr = json_array()))
		goto oom;
	for (int i = 0; i < pts; i++)
		rpm[i] = from + (to - from) * i / (pts - 1);
	for (size_t iw = 0; iw < nw; iw++) {
		double wob = json_number_value(json_array_get(wobs, iw));
		int bk = 0;
		/* the inner analyses honour cancel and deadline; progress is the WOB's share */
		eng_control sub = {0};
		if (ctx->ctl) {
			sub = *ctx->ctl;
			sub.progress = NULL;
		}
		if (!(w = json_pack("{s:f}", "wob_n", wob)))
			goto oom;
		if (api_critical_wob_json(k->name, model, wob, dist, from, to, pts, orders, no, margin,
					  ctx->ctl ? &sub : NULL, w, &bk, err) != 0)
			goto out;
		json_t *curves = NULL;
		if (!bk) {
			eng_lateral_params lp = {.modes = (int)json_integer_value(json_object_get(canon, "modes")),
						 .shape_points =
						     (int)json_integer_value(json_object_get(canon, "shape_points")),
						 .wob = wob,
						 .axial_load = dist ? ENG_LOAD_DISTRIBUTED : ENG_LOAD_UNIFORM};
			int st = eng_campbell_lateral(&model->m, &lp, ENG_SWEEP_RPM, rpm, pts, ctx->ctl ? &sub : NULL,
						      &c);
			if (st != ENG_OK) {
				api_error_engine(err, st, k->name);
				goto out;
			}
			curves = curves_json(c);
			eng_campbell_free(c);
			c = NULL;
		} else {
			curves = json_array();
		}
		if (!curves || json_object_set_new(w, "curves", curves) != 0)
			goto oom;
		/* every band of this WOB into the union over all WOBs */
		const json_t *ab = json_object_get(w, "avoid_bands");
		band *a2 = realloc(all, sizeof *all * (size_t)(na + (int)json_array_size(ab) + 1));
		if (!a2)
			goto oom;
		all = a2;
		for (size_t j = 0; j < json_array_size(ab); j++) {
			const json_t *b = json_array_get(ab, j);
			all[na++] = (band){json_number_value(json_object_get(b, "from_rpm")),
					   json_number_value(json_object_get(b, "to_rpm"))};
		}
		const json_t *fc = json_object_get(w, "first_critical_rpm");
		if (json_is_number(fc))
			first = fmin(first, json_number_value(fc));
		if (json_array_append_new(arr, w) != 0) {
			w = NULL;
			goto oom;
		}
		w = NULL;
		eng_control_progress(ctx->ctl, (double)(iw + 1) / (double)nw);
	}
	double widest = 0;
	int nm = merge_bands(all, na);
	json_t *safe = safe_json(all, nm, from, to, &widest);
	if (!safe)
		goto oom;
	json_t *ord = json_copy(json_object_get(canon, "orders"));
	res = json_pack("{s:f,s:f,s:f,s:o,s:s,s:o,s:o,s:o,s:i,s:f}", "rpm_from", from, "rpm_to", to, "margin",
			margin, "orders", ord, "axial_load", dist ? "distributed" : "uniform", "wobs", arr,
			"safe_at_all_wobs", safe, "first_critical_rpm", isfinite(first) ? json_real(first) : json_null(),
			"safe_windows", (int)json_array_size(safe), "widest_safe_window_rpm", widest);
	arr = NULL;
	if (!res)
		goto oom;
	bad |= json_object_set_new(
		   res, "units",
		   json_pack("{s:s,s:s,s:s,s:s,s:s}", "rpm", "rev/min", "wob_n", "N", "frequency_hz",
			     "Hz (null where the mode is outside the computed modes)", "margin",
			     "fraction of the critical rpm", "critical_speeds",
			     "rpm where order x rpm/60 equals a forward or backward whirl frequency at that "
			     "rpm (Wittrick-Williams count bisected)")) != 0;
	json_t *ign = ignored_json(&model->m);
	bad |= !ign || json_object_set_new(res, "ignored", ign) != 0;
	if (bad)
		goto oom;
	*result = res;
	res = NULL;
	rc = 0;
	goto out;
oom:
	api_error_set(err, 500, "engine_error", "", "%s: out of memory building the result", k->name);
out:
	api_free(rpm);
	free(all);
	json_decref(w);
	json_decref(arr);
	json_decref(res);
	eng_campbell_free(c);
	return rc;
}

int api_critical_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err)
{
	const json_t *wobs = json_object_get(result, "wobs");
	if (!json_is_array(wobs)) {
		api_error_set(err, 422, "invalid_value", "wobs", "the result has no WOBs");
		return -1;
	}
	api_buf_printf(b, "wob_n,mode,whirl,order,rpm,frequency_hz,band_from_rpm,band_to_rpm\n");
	for (size_t i = 0; i < json_array_size(wobs); i++) {
		const json_t *w = json_array_get(wobs, i), *cs = json_object_get(w, "critical_speeds");
		double wob = json_number_value(json_object_get(w, "wob_n"));
		if (json_is_true(json_object_get(w, "buckled")))
			api_buf_printf(b, "%.12g,,buckled,,,,%.12g,%.12g\n", wob,
				       json_number_value(json_object_get(result, "rpm_from")),
				       json_number_value(json_object_get(result, "rpm_to")));
		for (size_t j = 0; j < json_array_size(cs); j++) {
			const json_t *c = json_array_get(cs, j), *bd = json_object_get(c, "band_rpm");
			api_buf_printf(b, "%.12g,%lld,%s,%lld,%.12g,%.12g,%.12g,%.12g\n", wob,
				       (long long)json_integer_value(json_object_get(c, "mode")),
				       json_string_value(json_object_get(c, "whirl")),
				       (long long)json_integer_value(json_object_get(c, "order")),
				       json_number_value(json_object_get(c, "rpm")),
				       json_number_value(json_object_get(c, "frequency_hz")),
				       json_number_value(json_array_get(bd, 0)), json_number_value(json_array_get(bd, 1)));
		}
	}
	if (b->failed) {
		api_error_set(err, 500, "engine_error", "", "%s: the table is too large", k->name);
		return -1;
	}
	return 0;
}

/* The crossings of one WOB: per order and direction `points` counts plus CRIT_BISECTIONS
 * per crossing (CRIT_CROSSINGS assumed). Shared with campbell.lateral's cost. */
double api_critical_cost_wob(const api_model *model, int distributed, int points, int norders)
{
	double nodes = model->m.nsections + model->m.ncomponents + 2.0 + (distributed ? 200.0 : 0.0);
	double count = CRIT_COST_COUNT + nodes * CRIT_COST_NODE;
	return norders * 2.0 * (points + CRIT_CROSSINGS * CRIT_BISECTIONS) * count;
}

/* Per WOB: a Campbell sweep (points x both directions x modes) and the crossings. */
double api_critical_cost(const api_kind *k, const api_model *model, const json_t *canon)
{
	int dist = strcmp(json_string_value(json_object_get(canon, "axial_load")), "distributed") == 0;
	double nodes = model->m.nsections + model->m.ncomponents + 2.0 + (dist ? 200.0 : 0.0);
	int pts = (int)json_integer_value(json_object_get(canon, "points"));
	double modes = (double)json_integer_value(json_object_get(canon, "modes"));
	double nw = (double)json_array_size(json_object_get(canon, "wob"));
	int no = (int)json_array_size(json_object_get(canon, "orders"));
	(void)k;
	double campbell = pts * 2.0 * modes * (CRIT_COST_MODE + nodes * CRIT_COST_NODE);
	return CRIT_COST_JOB + nw * (campbell + api_critical_cost_wob(model, dist, pts, no));
}
