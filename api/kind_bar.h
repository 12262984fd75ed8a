/* api/kind_bar.h: what the kinds of the axial and torsional string share (response.frequency,
 * response.time, shock_absorber, identify.surface): points, grids, field and quantity words,
 * the chain between two points, tables of result arrays. Private to api/. */
#ifndef API_KIND_BAR_H
#define API_KIND_BAR_H

#include "bar.h"
#include "kinds.h"
#include "response.h"

/* "axial", "torsional", "lateral" (the field words) and the quantity words, NULL-ended. */
extern const char *const API_BAR_FIELDS[];
extern const char *const API_BAR_QUANTITIES[];

void api_bar_oom(api_error *err, const char *what);

/* obj[key] as one of words (NULL-terminated); def when absent (def < 0: required). */
int api_bar_get_word(const json_t *obj, const char *key, const char *const *words, int def, api_path *p,
		     int *out, api_error *err);

int api_bar_get_field(const json_t *params, api_path *p, const char *kind, eng_field *f, api_error *err);

/* A point {"at": length | "bit"}; *at = -1 for the bit. */
int api_bar_get_point(const json_t *params, const char *key, const char *const *extra, double L, api_path *p,
		      double *at, api_error *err);

json_t *api_bar_point_json(double at);

double api_bar_point_value(const json_t *canon, const char *key);

/* A frequency grid {"min", "max", "points"}. */
int api_bar_get_grid(const json_t *params, const char *key, api_path *p, double *lo, double *hi, int *n,
		     api_error *err);

json_t *api_bar_grid_json(double lo, double hi, int n);

void api_bar_grid_of(const json_t *canon, const char *key, double *lo, double *hi, int *n);

eng_field api_bar_canon_field(const json_t *canon);

eng_quantity api_bar_canon_quantity(const json_t *canon);

/* quantity at params.quantity or params.output.quantity */
int api_bar_get_quantity(const json_t *params, api_path *p, int *q, api_error *err);

const char *api_bar_unit_of(eng_field f, eng_quantity q);

/* The chain with the input and output points as masters. */
int api_bar_build(const eng_model *m, eng_field f, double in_at, double out_at, eng_chain **c,
		  eng_rsp_point *in, eng_rsp_point *out);

double api_bar_model_nodes(const api_model *model);

/* Rows of the parallel arrays names[0..ncol-1] of result. */
int api_bar_arrays_csv(const json_t *result, int ncol, const char *const *names, api_buf *b, const char *kind,
		       api_error *err);

#endif
