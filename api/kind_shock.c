/* api/kind_shock.c: kind shock_absorber (thesis sec. 3.2.7): bit displacement under a
 * constant bit force and bit force under a constant bit displacement, with and without
 * candidate shock subs, and the search for the best sub (points and fields as kind_bar.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "kind_bar.h"
#include "params.h"
#include "units.h"

/* A stiffness or damping of the field's kind (axial: N/m, N*s/m; torsional: per radian). */
#define BY_FIELD(a, t) {.dim_on = "field", .dim_words = API_BAR_FIELDS, .dims = {a, t}}
static const api_param_ext k_by_field = BY_FIELD(API_DIM_STIFFNESS, API_DIM_ROT_STIFFNESS),
			   c_by_field = BY_FIELD(API_DIM_DAMPING, API_DIM_ROT_DAMPING);
#undef BY_FIELD
#define KQ(key, ext, flags, def, doc)                                                                        \
	{key, API_P_QUANTITY, API_DIM_NONE, (flags) | API_P_EXT, 0, API_MAX_MAGNITUDE, def, API_P_MORE(ext), \
	 NULL, API_P_NOWHERE, doc}
#define AT_ROW(doc)                                                                                          \
	{"at", API_P_QUANTITY, API_DIM_LENGTH, API_P_BIT | API_P_HI_LENGTH, 0, API_MAX_STRING_LENGTH_M, 0, NULL, \
	 NULL, API_P_NOWHERE, doc}

/* An unnamed sub is "sub<i+1>". */
static int sub_check(const api_param *row, api_pctx *c, api_path *p, api_error *err)
{
	char name[32];
	if (json_object_get(c->canon, "name"))
		return 0;
	snprintf(name, sizeof name, "sub%zu", c->index + 1);
	if (json_object_set_new(c->canon, "name", json_string(name)) == 0)
		return 0;
	api_error_set(err, 500, "out_of_memory", "", "out of memory reading %s", p->s);
	return -1;
}
static const api_param_ext sub_ext = {.check = sub_check};
static const api_param sub_rows[] = {
    {"name", API_P_STRING, API_DIM_NONE, API_P_OPTIONAL, 0, API_MAX_NAME_CHARS, 0, NULL, NULL, API_P_NOWHERE,
     "default sub<i> (1-based)"},
    KQ("stiffness", k_by_field, API_P_REQUIRED | API_P_LO_OPEN, 0, "axial or torsional stiffness of the sub"),
    KQ("damping", c_by_field, 0, 0, "its damping"),
    AT_ROW("a length from the top, or \"bit\": directly above the bit"),
    API_PARAM_END_CHECK(sub_ext)};

/* rpm_max >= rpm_min */
static int operating_check(const api_param *row, api_pctx *c, api_path *p, api_error *err)
{
	if (!(json_number_value(json_object_get(c->canon, "rpm_max")) <
	      json_number_value(json_object_get(c->canon, "rpm_min"))))
		return 0;
	size_t old = api_path_key(p, "rpm_max");
	api_error_set(err, 422, "invalid_value", p->s, "%s must not be below rpm_min", p->s);
	api_path_pop(p, old);
	return -1;
}
static const api_param_ext operating_ext = {.check = operating_check};
/* a frequency quantity is Hz in SI: rpm_min "60 rpm" arrives as 1 Hz and the canonical form
 * keeps it under its own name, in Hz, so that it validates back to itself */
static const api_param operating_rows[] = {
    {"rpm_min", API_P_QUANTITY, API_DIM_FREQUENCY, API_P_REQUIRED, 0, RSP_MAX_FREQUENCY_HZ, 0, NULL, NULL,
     API_P_NOWHERE, "lowest rotation speed of the band"},
    {"rpm_max", API_P_QUANTITY, API_DIM_FREQUENCY, API_P_REQUIRED | API_P_LO_OPEN, 0, RSP_MAX_FREQUENCY_HZ, 0,
     NULL, NULL, API_P_NOWHERE, "highest rotation speed of the band"},
    {"order", API_P_QUANTITY, API_DIM_NONE, API_P_LO_OPEN, 0, 100, 1, NULL, NULL, API_P_NOWHERE,
     "the excitation is order x rpm"},
    {"band_points", API_P_INT, API_DIM_NONE, 0, 3, SHOCK_MAX_BAND_POINTS, 200, NULL, NULL, API_P_NOWHERE,
     "rotation speeds of the band"},
    API_PARAM_END_CHECK(operating_ext)};

/* damping_max defaults to damping_min; the ranges are ordered */
static int design_range_check(const api_param *row, api_pctx *c, api_path *p, api_error *err)
{
	double kmin = json_number_value(json_object_get(c->canon, "stiffness_min"));
	double kmax = json_number_value(json_object_get(c->canon, "stiffness_max"));
	double cmin = json_number_value(json_object_get(c->canon, "damping_min"));
	if (!json_object_get(c->canon, "damping_max") &&
	    json_object_set_new(c->canon, "damping_max", json_real(cmin)) != 0) {
		api_error_set(err, 500, "out_of_memory", "", "out of memory reading %s", p->s);
		return -1;
	}
	double cmax = json_number_value(json_object_get(c->canon, "damping_max"));
	if (!(kmax > kmin) || cmax < cmin || (cmax > cmin && !(cmin > 0))) {
		api_error_set(err, 422, "invalid_value", p->s,
			      "%s: stiffness_min < stiffness_max is required, and a damping range needs "
			      "0 < damping_min <= damping_max",
			      p->s);
		return -1;
	}
	return 0;
}
static const api_param_ext design_range_ext = {.check = design_range_check};
static const api_param design_rows[] = {
    KQ("stiffness_min", k_by_field, API_P_REQUIRED | API_P_LO_OPEN, 0, "lowest stiffness searched"),
    KQ("stiffness_max", k_by_field, API_P_REQUIRED | API_P_LO_OPEN, 0, "highest stiffness searched"),
    KQ("damping_min", c_by_field, 0, 0, "lowest damping searched"),
    KQ("damping_max", c_by_field, API_P_OPTIONAL, 0, "highest damping searched; default damping_min: damping fixed"),
    {"max_displacement_amplification", API_P_QUANTITY, API_DIM_NONE, API_P_REQUIRED | API_P_LO_OPEN, 0, 1e6, 0,
     NULL, NULL, API_P_NOWHERE, "limit of the peak bit displacement amplification"},
    AT_ROW("where the sub goes: a length from the top, or \"bit\""),
    API_PARAM_END_CHECK(design_range_ext)};
#undef KQ
#undef AT_ROW

/* params.design needs params.operating (the band to optimise over). */
static int design_check(const api_param *row, api_pctx *c, api_path *p, api_error *err)
{
	if (!json_object_get(c->canon, "design") || json_object_get(c->canon, "operating"))
		return 0;
	api_error_set(err, 422, "missing_field", "params.operating",
		      "params.operating is required with params.design (the band to optimise over)");
	return -1;
}
static const api_param_ext design_ext = {.check = design_check};

const api_param api_shock_params[] = {
    API_BAR_FIELD_ROW("axial or torsional subs"),
    {"frequency", API_P_OBJECT, API_DIM_NONE, API_P_REQUIRED, 0, 0, 0, NULL, api_bar_grid_rows, API_P_NOWHERE,
     "the frequency grid"},
    {"subs", API_P_ARRAY, API_DIM_NONE, 0, 0, SHOCK_MAX_SUBS, 0, NULL, sub_rows, API_P_NOWHERE,
     "candidate shock subs (none: the string alone)"},
    {"operating", API_P_OBJECT, API_DIM_NONE, API_P_OPTIONAL, 0, 0, 0, NULL, operating_rows, API_P_NOWHERE,
     "the band order x rpm for the summaries"},
    {"design", API_P_OBJECT, API_DIM_NONE, API_P_OPTIONAL | API_P_EXT, 0, 0, 0, API_P_MORE(design_ext),
     design_rows, API_P_NOWHERE,
     "search the stiffness (and damping) minimising the band-averaged bit force with the peak bit "
     "displacement amplification under a limit; needs operating"},
    API_PARAM_END};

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

int api_shock_normalise(const api_kind *k, const api_model *model, const json_t *params, json_t **canon,
			api_error *err)
{
	api_path p;
	*canon = NULL;
	api_path_init(&p, "params");
	if (!params) {
		api_error_set(err, 422, "missing_field", "params", "params is required (frequency, subs)");
		return -1;
	}
	return api_params_read_model(k->params, model, params, &p, canon, NULL, err);
}

/* Per sub: the grid and band points (1.5e-6 s per point and node); the design: ~60 band
 * evaluations (1-D) or ~400 (2-D), each band_points points. Factor 3 of margin. */
double api_shock_cost(const api_kind *k, const api_model *model, const json_t *canon)
{
	double lo, hi;
	int n;
	(void)k;
	api_bar_grid_of(canon, "frequency", &lo, &hi, &n);
	double subs = (double)json_array_size(json_object_get(canon, "subs")) + 1;
	const json_t *op = json_object_get(canon, "operating"), *d = json_object_get(canon, "design");
	double bp = op ? (double)json_integer_value(json_object_get(op, "band_points")) : 0;
	double evals = 0;
	if (d)
		evals = json_number_value(json_object_get(d, "damping_max")) >
				json_number_value(json_object_get(d, "damping_min"))
			    ? 400
			    : 60;
	/* bench/bench_cost.c: 0.18 us per node and evaluation (4.5 us was 22 to 30x high) */
	return 1e-3 + 0.18e-6 * api_bar_model_nodes(model) * (subs * (n + bp + 40) + evals * (bp + 40));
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
	eng_field f = api_bar_canon_field(canon);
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
	api_bar_grid_of(canon, "frequency", &lo, &hi, &n);
	fr = malloc(sizeof(double) * (size_t)n);
	if (!cand || !fr) {
		api_bar_oom(err, k->name);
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
		json_t *row = json_pack("{s:s,s:o,s:o,s:o}", "name", cs->name, "frequency_hz",
					api_json_doubles(fr, n, 1.0), "bit_displacement",
					api_json_doubles(cs->bit_displacement, n, 1.0), "bit_force",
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
	api_bar_oom(err, k->name);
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
