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

#define SHOCK_Q "\"type\":[\"number\",\"string\"]"
const char api_shock_schema[] =
    "{\"$schema\":\"https://json-schema.org/draft/2020-12/schema\",\"type\":\"object\","
    "\"additionalProperties\":false,\"required\":[\"frequency\"],\"properties\":{"
    "\"field\":{\"enum\":[\"axial\",\"torsional\"],\"default\":\"axial\"},"
    "\"subs\":{\"type\":\"array\",\"maxItems\":64,\"items\":{\"type\":\"object\",\"additionalProperties\":"
    "false,"
    "\"required\":[\"stiffness\"],\"properties\":{"
    "\"name\":{\"type\":\"string\"},\"stiffness\":{" SHOCK_Q "},\"damping\":{" SHOCK_Q ",\"default\":0},"
    "\"at\":{" SHOCK_Q
    ",\"default\":\"bit\",\"description\":\"a length from the top, or \\\"bit\\\": directly "
    "above the bit\"}}}},"
    "\"frequency\":{\"type\":\"object\",\"additionalProperties\":false,\"required\":[\"max\"],\"properties\":"
    "{"
    "\"min\":{" SHOCK_Q ",\"default\":0},\"max\":{" SHOCK_Q
    "},\"points\":{\"type\":\"integer\",\"minimum\":2,"
    "\"maximum\":20000,\"default\":500}}},"
    "\"operating\":{\"type\":\"object\",\"additionalProperties\":false,\"required\":[\"rpm_min\",\"rpm_max\"]"
    ","
    "\"description\":\"the band order x rpm for the summaries\","
    "\"properties\":{\"rpm_min\":{" SHOCK_Q "},\"rpm_max\":{" SHOCK_Q "},\"order\":{" SHOCK_Q
    ",\"default\":1},"
    "\"band_points\":{\"type\":\"integer\",\"minimum\":3,\"maximum\":5000,\"default\":200}}},"
    "\"design\":{\"type\":\"object\",\"additionalProperties\":false,\"required\":[\"stiffness_min\","
    "\"stiffness_max\",\"max_displacement_amplification\"],\"description\":\"search the stiffness (and "
    "damping) "
    "minimising the band-averaged bit force with the peak bit displacement amplification under a limit; "
    "needs "
    "operating\",\"properties\":{\"stiffness_min\":{" SHOCK_Q "},\"stiffness_max\":{" SHOCK_Q "},"
    "\"damping_min\":{" SHOCK_Q ",\"default\":0},"
    "\"damping_max\":{" SHOCK_Q ",\"description\":\"default damping_min: damping fixed\"},"
    "\"max_displacement_amplification\":{" SHOCK_Q "},\"at\":{" SHOCK_Q ",\"default\":\"bit\"}}}}}";
#undef SHOCK_Q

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

/* params.design (needs params.operating): the stiffness (and damping) range searched and
 * the amplification limit, into c. 0, -1 with err, or -2 out of memory. */
static int shock_design(const json_t *dv, const json_t *ov, api_dim ks, api_dim cs, double L, api_path *p,
			json_t *c, api_error *err)
{
	static const char *const k_des[] = {"stiffness_min",
					    "stiffness_max",
					    "damping_min",
					    "damping_max",
					    "max_displacement_amplification",
					    "at",
					    NULL};
	size_t old = api_path_key(p, "design");
	double kmin, kmax, cmin, cmax, lim, at;
	if (!ov) {
		api_error_set(err, 422, "missing_field", "params.operating",
			      "params.operating is required with params.design (the band to optimise over)");
		return -1;
	}
	if (api_check_object(dv, k_des, p, err) != 0 ||
	    api_get_quantity(dv, "stiffness_min", ks, API_P_REQUIRED | API_P_LO_OPEN, 0, API_MAX_MAGNITUDE, 0,
			     p, &kmin, NULL, err) != 0 ||
	    api_get_quantity(dv, "stiffness_max", ks, API_P_REQUIRED | API_P_LO_OPEN, 0, API_MAX_MAGNITUDE, 0,
			     p, &kmax, NULL, err) != 0 ||
	    api_get_quantity(dv, "damping_min", cs, 0, 0, API_MAX_MAGNITUDE, 0, p, &cmin, NULL, err) != 0 ||
	    api_get_quantity(dv, "damping_max", cs, 0, 0, API_MAX_MAGNITUDE, cmin, p, &cmax, NULL, err) !=
		0 ||
	    api_get_quantity(dv, "max_displacement_amplification", API_DIM_NONE,
			     API_P_REQUIRED | API_P_LO_OPEN, 0, 1e6, 0, p, &lim, NULL, err) != 0 ||
	    get_at(dv, L, p, &at, err) != 0)
		return -1;
	if (!(kmax > kmin) || cmax < cmin || (cmax > cmin && !(cmin > 0))) {
		api_error_set(err, 422, "invalid_value", p->s,
			      "%s: stiffness_min < stiffness_max is required, and a damping range needs "
			      "0 < damping_min <= damping_max",
			      p->s);
		return -1;
	}
	api_path_pop(p, old);
	if (json_object_set_new(c, "design",
				json_pack("{s:f,s:f,s:f,s:f,s:f,s:o}", "stiffness_min", kmin, "stiffness_max",
					  kmax, "damping_min", cmin, "damping_max", cmax,
					  "max_displacement_amplification", lim, "at",
					  at < 0 ? json_string("bit") : json_real(at))) != 0)
		return -2;
	return 0;
}

int api_shock_normalise(const api_kind *k, const api_model *model, const json_t *params, json_t **canon,
			api_error *err)
{
	static const char *const k_sub[] = {"name", "stiffness", "damping", "at", NULL};
	static const char *const k_op[] = {"rpm_min", "rpm_max", "order", "band_points", NULL};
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
	    api_bar_get_field(params, &p, k->name, &f, err) != 0 ||
	    api_bar_get_grid(params, "frequency", &p, &lo, &hi, &n, err) != 0)
		return -1;
	api_dim ks = f == ENG_FIELD_AXIAL ? API_DIM_STIFFNESS : API_DIM_ROT_STIFFNESS;
	api_dim cs = f == ENG_FIELD_AXIAL ? API_DIM_DAMPING : API_DIM_ROT_DAMPING;
	if (!(c = json_pack("{s:s,s:o}", "field", API_BAR_FIELDS[f == ENG_FIELD_AXIAL ? 0 : 1], "frequency",
			    api_bar_grid_json(lo, hi, n))))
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
			    api_get_quantity(s, "stiffness", ks, API_P_REQUIRED | API_P_LO_OPEN, 0,
					     API_MAX_MAGNITUDE, 0, &p, &kk, NULL, err) != 0 ||
			    api_get_quantity(s, "damping", cs, 0, 0, API_MAX_MAGNITUDE, 0, &p, &cc, NULL,
					     err) != 0 ||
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
		    api_get_quantity(ov, "rpm_min", API_DIM_FREQUENCY, API_P_REQUIRED, 0,
				     RSP_MAX_FREQUENCY_HZ, 0, &p, &rmin, NULL, err) != 0 ||
		    api_get_quantity(ov, "rpm_max", API_DIM_FREQUENCY, API_P_REQUIRED | API_P_LO_OPEN, 0,
				     RSP_MAX_FREQUENCY_HZ, 0, &p, &rmax, NULL, err) != 0 ||
		    api_get_quantity(ov, "order", API_DIM_NONE, API_P_LO_OPEN, 0, 100, 1, &p, &order, NULL,
				     err) != 0 ||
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
	int dr = dv ? shock_design(dv, ov, ks, cs, L, &p, c, err) : 0;
	if (dr == -2)
		goto oom;
	if (dr != 0)
		goto fail;
	*canon = c;
	return 0;
oom:
	api_bar_oom(err, k->name);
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
