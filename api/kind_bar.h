/* api/kind_bar.h: what the kinds of the axial and torsional string share (response.frequency,
 * response.time, shock_absorber, identify.surface): points, grids, field and quantity words,
 * the chain between two points, tables of result arrays. Private to api/. */
#ifndef API_KIND_BAR_H
#define API_KIND_BAR_H

#include "bar.h"
#include "kinds.h"
#include "params.h"
#include "response.h"

/* "axial", "torsional", "lateral" (the field words) and the quantity words, NULL-ended. */
extern const char *const API_BAR_FIELDS[];
extern const char *const API_BAR_QUANTITIES[];

/* Rows shared by these kinds (params.h):
 * - api_bar_field_ext: params.field, "axial" (default) or "torsional" ("lateral" is refused
 *   until the lateral chain has an internal-force function); its row is API_BAR_FIELD_ROW;
 * - api_bar_point_rows: a point {"at": a length within the string | "bit"};
 * - api_bar_output_rows: the output point, which may name the quantity;
 * - api_bar_quantity_ext: params.quantity (OPTIONAL row): the word at params.quantity or
 *   output.quantity (both given: they must agree), canonical at params.quantity only;
 * - api_bar_grid_rows: a frequency grid {"min" (0), "max" > min, "points"}. */
extern const api_param_ext api_bar_field_ext, api_bar_quantity_ext;
extern const api_param api_bar_point_rows[], api_bar_output_rows[], api_bar_grid_rows[];
#define API_BAR_FIELD_ROW(doc)                                                                               \
	{                                                                                                    \
		"field", API_P_ENUM, API_DIM_NONE, API_P_EXT, 0, API_MAX_STRING_CHARS, 0,                    \
		    API_P_MORE(api_bar_field_ext), NULL, API_P_NOWHERE, doc                                  \
	}
#define API_BAR_QUANTITY_ROW                                                                                 \
	{                                                                                                    \
		"quantity", API_P_ENUM, API_DIM_NONE, API_P_EXT | API_P_OPTIONAL, 0, API_MAX_STRING_CHARS, 0, \
		    API_P_MORE(api_bar_quantity_ext), NULL, API_P_NOWHERE,                                   \
		    "at the output (default displacement; or output.quantity); force is the internal "     \
		    "force (tension) or transmitted torque"                                                  \
	}

/* Fills err with a 500 "out_of_memory" for what (the kind's name). */
void api_bar_oom(api_error *err, const char *what);

/* The "at" of canonical point canon[key]: metres, or -1 for the bit. */
double api_bar_point_value(const json_t *canon, const char *key);

/* The grid canon[key] back into lo, hi (Hz) and n. */
void api_bar_grid_of(const json_t *canon, const char *key, double *lo, double *hi, int *n);

/* The field and the quantity of canonical params. */
eng_field api_bar_canon_field(const json_t *canon);

eng_quantity api_bar_canon_quantity(const json_t *canon);

/* The SI unit of quantity q of field f ("m/s", "rad/s2", "N*m"): static string. */
const char *api_bar_unit_of(eng_field f, eng_quantity q);

/* The chain of the model's field f with the input and output points (-1: the bit) as
 * masters, in *c (caller frees with eng_chain_free); an engine status. */
int api_bar_build(const eng_model *m, eng_field f, double in_at, double out_at, eng_chain **c,
		  eng_rsp_point *in, eng_rsp_point *out);

/* Nodes of the model's chain, for the cost estimates (an upper bound). */
double api_bar_model_nodes(const api_model *model);

/* The parallel arrays names[0..ncol-1] (ncol <= 8) of result as CSV rows into b (a header line first).
 * 0, or -1 with err (422 when an array is missing, 500 when the table is too large). */
int api_bar_arrays_csv(const json_t *result, int ncol, const char *const *names, api_buf *b, const char *kind,
		       api_error *err);

#endif
