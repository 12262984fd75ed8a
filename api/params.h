/* api/params.h: a request parameter is one row of a table; from the rows come validation with
 * paths, unknown-key refusal, defaults, the canonical JSON, the JSON Schema of /api/v1/kinds
 * and the copy into the engine's parameter struct. Private to api/.
 *
 * How to add a parameter to a kind whose params are a table (modal.axial and .torsional in
 * kind_modal.c; modal.lateral, campbell.lateral and buckling in kind_lateral.c;
 * whirl.kinematics in kind_whirl.c; whirl.fem in kind_whirl_fem.c; the other kinds still
 * read theirs by hand, through the same quantity reader):
 *   1. Add one row to the kind's `api_param` table (ended by API_PARAM_END):
 *        {"max_frequency", API_P_QUANTITY, API_DIM_FREQUENCY, API_P_LO_OPEN | API_P_NULL_DEFAULT,
 *         0, API_MAX_FREQUENCY_BAR_HZ, 0, NULL, NULL, API_P_AT(eng_modal_params, max_frequency),
 *         "upper end of the band; modes above it are not reported"},
 *      key, type, dimension (api/units.h), flags, bounds lo/hi (a cap past hi is
 *      "limit_exceeded" unless API_P_HI_INVALID: then hi is a bound of physics), default,
 *      enum words, sub-table (API_P_OBJECT, API_P_ARRAY), where it goes in the engine struct
 *      (API_P_AT(type, member), or API_P_NOWHERE) and the sentence the schema shows.
 *      A new cap goes to api/limits.h with its reason.
 *   2. That is all for validation, defaults, canonical form, schema and copy: the kind's
 *      normalise calls api_params_read and its run api_params_copy. Only a check between
 *      parameters (modes x shape_points) is code, in the kind's normalise after the read.
 *   3. The rows put every key in the canonical form, defaults filled: a new row changes the
 *      canonical form (so the cache key) of every stored request of the kind, whose results
 *      are then computed once more. That is correct (the new parameter enters the result),
 *      but say it in the commit; bump API_REVISION (api/job.c) only when a result's meaning
 *      changes.
 *   4. Add a case to tests/api/cases (accepted, and one refused at the new path).
 *
 * The quantity fields of every request (models included) go through api_param_quantity or
 * its row-less forms api_get_quantity / api_check_quantity: one reader, one set of messages
 * (left: a few unbounded array elements, which call the grammar, api_quantity, themselves;
 * lateral's rpm, whose bare number is rev/min, is an API_P_RPM row). */
#ifndef API_PARAMS_H
#define API_PARAMS_H

#include <stddef.h>

#include "api_int.h"
#include "units.h"

typedef enum {
	API_P_QUANTITY, /* a number in SI or "<number> <unit>" of the row's dim: double */
	API_P_NUMBER,	/* a plain JSON number (no unit, no string): double */
	API_P_INT,	/* an integral JSON number: int */
	API_P_ENUM,	/* one of the row's words: int (its index); canonical: the word */
	API_P_BOOL,	/* true or false: int (0, 1); canonical: the boolean */
	API_P_STRING,	/* a string of at most hi bytes without NUL; canonical: the string */
	API_P_OBJECT,	/* an object read by the row's sub-table */
	API_P_ARRAY	/* an array of lo..hi objects, each read by the row's sub-table; a
			   sub-table of one row with the key "" reads scalar items by that row */
} api_param_type;

enum {
	API_P_REQUIRED = 1u << 0,     /* absent is 422 "missing_field" */
	API_P_NULL_ABSENT = 1u << 1,  /* JSON null reads as absent */
	API_P_LO_OPEN = 1u << 2,      /* lo excluded: x > lo */
	API_P_HI_INVALID = 1u << 3,   /* past hi is "invalid_value" (physics), not "limit_exceeded" */
	API_P_RIGID = 1u << 4,	      /* the string "rigid" is +INFINITY (a rigid spring) */
	API_P_NULL_DEFAULT = 1u << 5, /* absent (or null) is null in the canonical form; the engine
					 struct gets def (the engine's "not given": 0, NAN) */
	API_P_NO_LO = 1u << 6,	      /* no lower bound (lo is ignored) */
	API_P_BIT = 1u << 7,	      /* the string "bit" is allowed (a point at the bit), and is the
					 default: canonical "bit", NAN in the engine struct */
	API_P_RPM = 1u << 8	      /* a rotation speed in rev/min (lo, hi, def too): a bare number
					 is rev/min, kept as written; a string is a frequency with
					 its unit, converted (API_DIM_FREQUENCY rows) */
};

/* Where a row's value goes in the engine struct (offset), or nowhere. */
#define API_P_AT(type, member) ((ptrdiff_t)offsetof(type, member))
#define API_P_NOWHERE	       ((ptrdiff_t)-1)

typedef struct api_param {
	const char *key; /* NULL ends a table */
	api_param_type type;
	api_dim dim; /* API_P_QUANTITY; API_DIM_NONE otherwise */
	unsigned flags;
	double lo, hi;		     /* bounds in SI (INT: integers; STRING: hi is the length cap;
					ARRAY: item counts) */
	double def;		     /* default when absent and not required (ENUM: word index) */
	const char *const *words;    /* API_P_ENUM: NULL-terminated */
	const struct api_param *sub; /* API_P_OBJECT / API_P_ARRAY: the nested rows */
	ptrdiff_t offset;	     /* into the engine struct: double (QUANTITY, NUMBER) or int
					(INT, ENUM); API_P_NOWHERE */
	const char *doc;	     /* the schema's description */
} api_param;

#define API_PARAM_END                                                                                        \
	{                                                                                                    \
		NULL, API_P_QUANTITY, API_DIM_NONE, 0, 0, 0, 0, NULL, NULL, API_P_NOWHERE, NULL              \
	}

/* The one quantity reader: obj[row->key] (obj may be NULL: every key absent) as a
 * QUANTITY or NUMBER row says. Absent (or null with API_P_NULL_ABSENT): row->def and
 * *present = 0, or 422 "missing_field" when API_P_REQUIRED. Then the bounds: below lo
 * "invalid_value", past hi "limit_exceeded" (or "invalid_value" with API_P_HI_INVALID), the
 * message echoing what the user wrote. The value is SI, rounded to canonical digits.
 * present may be NULL. 0, or -1 with err at p + key. */
int api_param_quantity(const json_t *obj, const api_param *row, api_path *p, double *out, int *present,
		       api_error *err);

/* A value v that is present, read and checked by the row (QUANTITY or NUMBER), at path. */
int api_param_value(const json_t *v, const api_param *row, const char *path, double *out, api_error *err);

/* api_param_quantity for a quantity without a table row (a field read by hand): the row
 * {key, API_P_QUANTITY, dim, flags, lo, hi, def}. */
int api_get_quantity(const json_t *obj, const char *key, api_dim dim, unsigned flags, double lo, double hi,
		     double def, api_path *p, double *out, int *present, api_error *err);
/* api_param_value for such a quantity (an array element, a value already in hand). */
int api_check_quantity(const json_t *v, api_dim dim, unsigned flags, double lo, double hi, const char *path,
		       double *out, api_error *err);

/* An INT row: integral, in [lo, hi] (past hi "limit_exceeded"); def when absent. */
int api_param_int(const json_t *obj, const api_param *row, api_path *p, int *out, int *present,
		  api_error *err);

/* An ENUM row: one of row->words, its index in *out; def when absent. A string longer than
 * API_ENUM_MAX_LEN is "limit_exceeded", any other non-word "invalid_value". */
int api_param_enum(const json_t *obj, const api_param *row, api_path *p, int *out, int *present,
		   api_error *err);

/* Reads the object v (NULL: every key absent) by the rows at path p: refuses keys that are
 * no row's ("unknown_field" at the key), reads every row, and returns in *canon a new
 * object holding every row's canonical value (defaults filled; NULL_DEFAULT rows null).
 * When dst is not NULL, each row with an offset gets its value there. 0, or -1 with err
 * (*canon NULL). */
int api_params_read(const api_param *rows, const json_t *v, api_path *p, json_t **canon, void *dst,
		    api_error *err);

/* v is an object whose every key is a row's: else 422 "invalid_value" (not an object) or
 * "unknown_field" at the key (the first check of api_params_read, alone: for a kind that
 * must refuse unknown keys before it picks the table its values are read by). */
int api_params_check_keys(const api_param *rows, const json_t *v, api_path *p, api_error *err);

/* The canonical object (as api_params_read made it) into dst by the rows' offsets:
 * numbers as doubles (null: the row's def), integers as int, words as their index. */
void api_params_copy(const api_param *rows, const json_t *canon, void *dst);

/* The JSON Schema (2020-12) of an object read by the rows: new reference, NULL on memory
 * failure. Quantities are {"type":["number","string"]} with "x-dimension" and "x-unit"
 * (the SI unit a bare number means); bounds become minimum/maximum (exclusiveMinimum when
 * API_P_LO_OPEN), defaults "default", enums "enum". */
json_t *api_params_schema(const api_param *rows);

#endif
