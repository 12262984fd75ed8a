/* api/params.h: a request parameter is one row of a table; from the rows come validation with
 * paths, unknown-key refusal, defaults, the canonical JSON, the JSON Schema of /api/v1/kinds
 * and the copy into the engine's parameter struct. Private to api/.
 *
 * How to add a parameter (every kind's params are a table; docs/ARCHITECTURE.md says the same
 * with the row types and flags at length):
 *   1. Add one row to the kind's `api_param` table (ended by API_PARAM_END):
 *        {"max_frequency", API_P_QUANTITY, API_DIM_FREQUENCY, API_P_LO_OPEN | API_P_NULL_DEFAULT,
 *         0, API_MAX_FREQUENCY_BAR_HZ, 0, NULL, NULL, API_P_AT(eng_modal_params, max_frequency),
 *         "upper end of the band; modes above it are not reported"},
 *      key, type, dimension (api/units.h), flags, bounds lo/hi (a cap past hi is
 *      "limit_exceeded" unless API_P_HI_INVALID: then hi is a bound of physics), default,
 *      enum words, sub-table (API_P_OBJECT, API_P_ARRAY, API_P_LIST), where it goes in the
 *      engine struct (API_P_AT(type, member), or API_P_NOWHERE) and the sentence the schema
 *      shows. A row that applies for some words of an enum only, whose dimension follows an
 *      enum, or that needs a check between fields points to an api_param_ext (API_P_EXT).
 *      A new cap goes to api/limits.h with its reason.
 *   2. That is all for validation, defaults, canonical form, schema and copy: the kind's
 *      normalise calls api_params_read (api_params_read_model for a kind with a model) and
 *      its run api_params_copy. Only a check between parameters is code: an ext's check,
 *      or the kind's normalise after the read.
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
	API_P_ENUM,	/* one of the row's words: int (its index); canonical: the word. A string
			   longer than hi (API_ENUM_MAX_LEN when hi is 0) is "limit_exceeded" */
	API_P_BOOL,	/* true or false: int (0, 1); canonical: the boolean */
	API_P_STRING,	/* a string of at most hi bytes without NUL; canonical: the string */
	API_P_OBJECT,	/* an object read by the row's sub-table */
	API_P_ARRAY,	/* an array of lo..hi objects, each read by the row's sub-table */
	API_P_LIST,	/* an array of lo..hi scalars, each read by sub[0] (a QUANTITY, NUMBER or INT row
			   whose key names the items in messages); canonical: the array */
	API_P_UNIT	/* a unit string of the row's dim (api_unit_lookup), at most hi bytes;
			   canonical: the string as written (it is read again at run time) */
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
	API_P_RPM = 1u << 8,	      /* a rotation speed in rev/min (lo, hi, def too): a bare number
					 is rev/min, kept as written; a string is a frequency with
					 its unit, converted (API_DIM_FREQUENCY rows) */
	API_P_OPTIONAL = 1u << 9,     /* absent (or null with NULL_ABSENT) is meaningful: the key is
					 left out of the canonical form (the engine struct gets def);
					 REQUIRED (by required_when) wins */
	API_P_HI_LENGTH = 1u << 10,   /* hi is the model's string length (a point on the string);
					 the row's own hi applies when there is no model */
	API_P_NOT_WITH_MODEL = 1u << 11, /* with a model the value comes from it: the row is read
					    (so checked) but present is "invalid_value", and it is
					    left out of the canonical form */
	API_P_EXT = 1u << 12,	      /* the row's words slot holds an api_param_ext (API_P_MORE) */
	API_P_MISSING_INVALID = 1u << 13, /* ARRAY, LIST: absent (required) is "invalid_value", not
					     "missing_field" (and HI_INVALID: too many items too) */
	API_P_SHAPE_AT_OBJECT = 1u << 14, /* ARRAY, LIST: absent, not an array or a wrong item count
					     is reported at the enclosing object (arrays that are the
					     columns of one table) */
	API_P_INHERIT = 1u << 15	  /* QUANTITY, NUMBER: absent, the value the engine struct
					     holds before the read (a default the caller takes from
					     another param: a section's material from the model's)
					     is kept and written to the canonical form */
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
					(INT, ENUM, BOOL); an OBJECT row's offset is where its
					sub-table's own offsets start (API_P_NOWHERE: the same
					struct); API_P_NOWHERE */
	const char *doc;	     /* the schema's description */
} api_param;

/* What a few rows need besides the plain columns, pointed to by the words slot of a row
 * flagged API_P_EXT (written API_P_MORE(ext) there, so that every table keeps its eleven
 * columns). All of it is data but `check`:
 * - a row that applies only for some words of an ENUM read before it (`when_on`, in this
 *   object or an enclosing one): elsewhere its key is "unknown_field" and it is left out of
 *   the canonical form; `required_when` makes it required for some of them. Two rows may
 *   share a key when they apply for different words (a bound that depends on a type);
 * - a dimension that depends on an ENUM read before (`dim_on`): dims[i] for its word i
 *   (an excitation amplitude is a force or a torque as params.field says);
 * - `check`, for a rule between fields that is no bound: called after the row is read
 *   (after the whole object for the API_PARAM_END_CHECK row ending a table) with the
 *   reading context and the path of the object read. 0, or -1 with err. */
#define API_P_MAX_WORDS 8
struct api_pctx;
typedef struct api_param_ext {
	const char *const *words;    /* an ENUM row's words (its own words slot holds this) */
	const char *when_on;	     /* NULL: the row always applies */
	const char *const *on_words; /* the words of when_on */
	unsigned when;		     /* bit i: applies when when_on is word i */
	unsigned required_when;	     /* bit i: required when when_on is word i */
	const char *dim_on;	     /* NULL: the row's dim */
	const char *const *dim_words; /* the words of dim_on */
	api_dim dims[API_P_MAX_WORDS]; /* the dimension for word i of dim_on */
	int (*check)(const struct api_param *row, struct api_pctx *c, api_path *p, api_error *err);
} api_param_ext;

#define API_P_MORE(ext) ((const char *const *)(const void *)&(ext))

/* The reading of one object, as a check callback sees it. */
typedef struct api_pctx {
	const api_model *model;	    /* NULL: no model */
	const json_t *in;	    /* the user's object (NULL: every key absent) */
	json_t *canon;		    /* its canonical object so far (rows in table order) */
	const struct api_pctx *up;  /* the enclosing object's reading, NULL at the top */
	void *dst;		    /* the engine struct, or NULL */
	size_t index;		    /* an array item's index in its array; (size_t)-1 otherwise */
} api_pctx;

/* The canonical value of key in c's object or the nearest enclosing one that has it; NULL
 * when none has (read so far). */
const json_t *api_pctx_get(const api_pctx *c, const char *key);

#define API_PARAM_END                                                                                        \
	{                                                                                                    \
		NULL, API_P_QUANTITY, API_DIM_NONE, 0, 0, 0, 0, NULL, NULL, API_P_NOWHERE, NULL              \
	}
/* The end of a table whose object has a check between its fields (ext.check). */
#define API_PARAM_END_CHECK(ext)                                                                             \
	{                                                                                                    \
		NULL, API_P_QUANTITY, API_DIM_NONE, API_P_EXT, 0, 0, 0, API_P_MORE(ext), NULL, API_P_NOWHERE, \
		    NULL                                                                                     \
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
/* api_params_read for a kind with a model (NULL: none): API_P_HI_LENGTH bounds and
 * API_P_NOT_WITH_MODEL rows follow it, and check callbacks see it. */
int api_params_read_model(const api_param *rows, const api_model *model, const json_t *v, api_path *p,
			  json_t **canon, void *dst, api_error *err);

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
