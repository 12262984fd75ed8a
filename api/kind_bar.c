/* api/kind_bar.c: the readers and helpers shared by the kinds of the axial and torsional
 * string (kind_bar.h): points on the string, frequency grids, field and quantity words. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "kind_bar.h"
#include "params.h"
#include "units.h"
/* A 500 out_of_memory for what. */
void api_bar_oom(api_error *err, const char *what)
{
	api_error_set(err, 500, "out_of_memory", "", "%s: out of memory", what);
}

const char *const API_BAR_FIELDS[] = {"axial", "torsional", "lateral", NULL};
const char *const API_BAR_QUANTITIES[] = {"displacement", "velocity", "acceleration", "force", NULL};

/* params.field is not "lateral" (not on the response engine yet). */
static int field_check(const api_param *row, api_pctx *c, api_path *p, api_error *err)
{
	const char *f = json_string_value(json_object_get(c->canon, "field"));
	if (!f || strcmp(f, "lateral") != 0)
		return 0;
	size_t old = api_path_key(p, "field");
	api_error_set(err, 422, "invalid_value", p->s,
		      "%s: the lateral field is not available for this kind yet (use axial or torsional)", p->s);
	api_path_pop(p, old);
	return -1;
}

const api_param_ext api_bar_field_ext = {.words = API_BAR_FIELDS, .check = field_check};

/* params.quantity and output.quantity agree; the word goes to params.quantity. */
static int quantity_check(const api_param *row, api_pctx *c, api_path *p, api_error *err)
{
	json_t *out = json_object_get(c->canon, "output");
	const json_t *qo = json_object_get(out, "quantity"), *qt = json_object_get(c->canon, "quantity");
	int rc = 0;
	if (qo && qt && !json_equal(qo, qt)) {
		size_t old = api_path_key(p, "output");
		api_path_key(p, "quantity");
		api_error_set(err, 422, "invalid_value", p->s, "%s disagrees with params.quantity", p->s);
		api_path_pop(p, old);
		return -1;
	}
	if (!qt)
		rc = json_object_set_new(c->canon, "quantity", qo ? json_incref((json_t *)qo) : json_string("displacement"));
	if (rc == 0 && qo)
		rc = json_object_del(out, "quantity");
	if (rc != 0)
		api_error_set(err, 500, "out_of_memory", "", "out of memory reading params.quantity");
	return rc;
}

const api_param_ext api_bar_quantity_ext = {.words = API_BAR_QUANTITIES, .check = quantity_check};

#define BAR_AT_ROW                                                                                           \
	{                                                                                                    \
		"at", API_P_QUANTITY, API_DIM_LENGTH, API_P_REQUIRED | API_P_BIT | API_P_HI_LENGTH, 0,      \
		    API_MAX_STRING_LENGTH_M, 0, NULL, NULL, API_P_NOWHERE,                                  \
		    "length from the top (within the string), or \"bit\""                                  \
	}
const api_param api_bar_point_rows[] = {BAR_AT_ROW, API_PARAM_END};
const api_param api_bar_output_rows[] = {
    BAR_AT_ROW,
    {"quantity", API_P_ENUM, API_DIM_NONE, API_P_OPTIONAL, 0, API_MAX_STRING_CHARS, 0, API_BAR_QUANTITIES,
     NULL, API_P_NOWHERE, "the quantity at the output, as params.quantity"},
    API_PARAM_END};
#undef BAR_AT_ROW

/* grid.max > grid.min */
static int grid_check(const api_param *row, api_pctx *c, api_path *p, api_error *err)
{
	if (json_number_value(json_object_get(c->canon, "max")) > json_number_value(json_object_get(c->canon, "min")))
		return 0;
	size_t old = api_path_key(p, "max");
	api_error_set(err, 422, "invalid_value", p->s, "%s must be greater than min", p->s);
	api_path_pop(p, old);
	return -1;
}

static const api_param_ext grid_ext = {.check = grid_check};
const api_param api_bar_grid_rows[] = {
    {"min", API_P_QUANTITY, API_DIM_FREQUENCY, 0, 0, RSP_MAX_FREQUENCY_HZ, 0, NULL, NULL, API_P_NOWHERE,
     "lowest frequency of the grid"},
    {"max", API_P_QUANTITY, API_DIM_FREQUENCY, API_P_REQUIRED | API_P_LO_OPEN, 0, RSP_MAX_FREQUENCY_HZ, 0, NULL,
     NULL, API_P_NOWHERE, "highest frequency of the grid, above min"},
    {"points", API_P_INT, API_DIM_NONE, 0, 2, RSP_MAX_POINTS, RSP_DEFAULT_POINTS, NULL, NULL, API_P_NOWHERE,
     "frequencies of the grid, evenly spaced from min to max"},
    API_PARAM_END_CHECK(grid_ext)};

double api_bar_point_value(const json_t *canon, const char *key)
{
	const json_t *a = json_object_get(json_object_get(canon, key), "at");
	return json_is_string(a) ? -1 : json_number_value(a);
}

void api_bar_grid_of(const json_t *canon, const char *key, double *lo, double *hi, int *n)
{
	const json_t *g = json_object_get(canon, key);
	*lo = json_number_value(json_object_get(g, "min"));
	*hi = json_number_value(json_object_get(g, "max"));
	*n = (int)json_integer_value(json_object_get(g, "points"));
}

eng_field api_bar_canon_field(const json_t *canon)
{
	const char *f = json_string_value(json_object_get(canon, "field"));
	return f && strcmp(f, "torsional") == 0 ? ENG_FIELD_TORSIONAL : ENG_FIELD_AXIAL;
}

eng_quantity api_bar_canon_quantity(const json_t *canon)
{
	const char *q = json_string_value(json_object_get(canon, "quantity"));
	for (int i = 0; q && API_BAR_QUANTITIES[i]; i++)
		if (strcmp(q, API_BAR_QUANTITIES[i]) == 0)
			return (eng_quantity)i;
	return ENG_QTY_DISPLACEMENT;
}

const char *api_bar_unit_of(eng_field f, eng_quantity q)
{
	int ax = f == ENG_FIELD_AXIAL;
	switch (q) {
	case ENG_QTY_VELOCITY:
		return ax ? "m/s" : "rad/s";
	case ENG_QTY_ACCELERATION:
		return ax ? "m/s2" : "rad/s2";
	case ENG_QTY_FORCE:
		return ax ? "N" : "N*m";
	default:
		return ax ? "m" : "rad";
	}
}

/* The chain with the input and output points as masters. */
int api_bar_build(const eng_model *m, eng_field f, double in_at, double out_at, eng_chain **c,
		  eng_rsp_point *in, eng_rsp_point *out)
{
	double at[2];
	int node[2] = {-1, -1}, n = 0;
	if (in_at >= 0)
		at[n++] = in_at;
	if (out_at >= 0)
		at[n++] = out_at;
	int st = eng_bar_chain_alloc(m, f, at, n, NULL, 0, c, node);
	if (st)
		return st;
	int bit = eng_chain_nnodes(*c) - 1, k = 0;
	in->node = in_at >= 0 ? node[k++] : bit;
	out->node = out_at >= 0 ? node[k] : bit;
	in->dof = out->dof = 0;
	return eng_rsp_master_index(*c, *in) < 0 ? ENG_EINVAL : ENG_OK; /* a fixed input point */
}

double api_bar_model_nodes(const api_model *model)
{
	return model->m.nsections + model->m.ncomponents + 4.0;
}

/* Rows of the parallel arrays names[0..ncol-1] of result. */
int api_bar_arrays_csv(const json_t *result, int ncol, const char *const *names, api_buf *b, const char *kind,
		       api_error *err)
{
	const json_t *a[8];
	size_t n = 0;
	for (int j = 0; j < ncol; j++) {
		a[j] = json_object_get(result, names[j]);
		if (!json_is_array(a[j])) {
			api_error_set(err, 422, "invalid_value", names[j], "the result has no %s array",
				      names[j]);
			return -1;
		}
		n = j == 0 ? json_array_size(a[j]) : (json_array_size(a[j]) < n ? json_array_size(a[j]) : n);
	}
	for (int j = 0; j < ncol; j++)
		api_buf_printf(b, "%s%s", j ? "," : "", names[j]);
	api_buf_printf(b, "\n");
	for (size_t i = 0; i < n && !b->failed; i++)
		for (int j = 0; j < ncol; j++)
			api_buf_printf(b, "%.12g%s", json_number_value(json_array_get(a[j], i)),
				       j + 1 < ncol ? "," : "\n");
	if (b->failed) {
		api_error_set(err, 500, "engine_error", "", "%s: the table is too large", kind);
		return -1;
	}
	return 0;
}
