/* api/api_int.h: declarations shared by the files of api/ and by nothing else: field paths,
 * allocation, growable buffers, the parsed model, the job-kind table row. */
#ifndef API_INT_H
#define API_INT_H

#include <jansson.h>
#include <stddef.h>

#include "api.h"
#include "eng.h"
#include "limits.h"
#include "survey.h"

/* ---- Field paths for error messages: "model.sections[2].inner_diameter" ------------- */
typedef struct {
	char s[256];
	size_t n; /* strlen(s) */
} api_path;

/* Starts a path at root ("" for the whole request). */
void api_path_init(api_path *p, const char *root);
/* Appends ".key" (or "key" at the root) / "[i]"; returns the previous length for
 * api_path_pop. A path that would overflow is truncated, never overrun. */
size_t api_path_key(api_path *p, const char *key);
size_t api_path_index(api_path *p, size_t i);
void api_path_pop(api_path *p, size_t len);

/* ---- Allocation: through the functions registered with jansson (json_set_alloc_funcs),
 * so one hook sees every allocation of the request parsers (the chaos test uses it). ---- */
void *api_malloc(size_t n);
void *api_calloc(size_t count, size_t size); /* zeroed; NULL on overflow */
void api_free(void *p);
char *api_strdup(const char *s);

/* ---- A growable text buffer with a cap (curl's dynbuf): plain malloc, since what it
 * builds is handed to callers who free() it. ------------------------------------------ */
typedef struct {
	char *s;
	size_t len, cap, max;
	int failed; /* an append failed (memory or the cap): the buffer is unusable */
} api_buf;

void api_buf_init(api_buf *b, size_t max);
/* printf-style append; returns 0, or -1 (and sets failed) on memory or cap. */
int api_buf_printf(api_buf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
int api_buf_append(api_buf *b, const char *s, size_t n);
/* Steals the text (NUL-terminated, caller frees with free()); the buffer is emptied. */
char *api_buf_steal(api_buf *b);
void api_buf_free(api_buf *b);

/* Trims a trailing incomplete UTF-8 sequence left by truncation (jansson only accepts
 * valid UTF-8 strings). */
void api_utf8_trim(char *s);

/* A new JSON array of x[0..n) times scale for a result (a non-finite value becomes null,
 * since JSON has no NaN). NULL on memory failure. */
json_t *api_json_doubles(const double *x, size_t n, double scale);
/* The two-sided spectrum of a simulated whirl orbit (time t, centre x + i y, n samples
 * uniform in time) over t >= t_start, by the engine (eng_whirlid_orbit_spectrum): {"of",
 * "frequency_hz", "psd_m2_hz"}, or NULL when the window is too short (fewer than 16 samples)
 * or memory runs out. */
json_t *api_orbit_spectrum_json(const double *t, const double *x, const double *y, int n, double t_start);

/* The "ignored" list of a result: appends the request path `what` (i < 0) or
 * "model.components[i]" + what to list when cond; sets *oom on memory failure. */
void api_ignore_path(json_t *list, int cond, const char *what, int i, int *oom);
/* Does an axial or torsional end say anything (fixed, mass, spring or damper)? */
int api_end1_set(const eng_end1 *e);

/* ---- Canonical numbers (canonical.c) ------------------------------------------------ */
/* x rounded to API_CANONICAL_DIGITS significant digits (idempotent; 0, inf unchanged). */
double api_round_sig(double x);
/* A new JSON value for an SI quantity already rounded: a real, or "rigid" for +INFINITY. */
json_t *api_json_quantity(double si);
/* Canonical text of a request tree: keys sorted, compact, reals with 17 digits.
 * New string (api_free), NULL on memory failure. */
char *api_canonical_dump(const json_t *request);
/* Lowercase hex SHA-256 of canonical + "\n" + api_version() into hex[65]. */
void api_cache_key(const char *canonical, char hex[65]);

/* ---- Small JSON readers shared by the parsers (params.c, model.c) ------------------- */
/* 0 when v is an object whose keys are all in keys (NULL-terminated); else -1 with 422
 * "invalid_value" (not an object) or "unknown_field" (path of the key). */
int api_check_object(const json_t *v, const char *const *keys, api_path *p, api_error *err);
/* An integer field (integral JSON number) in [lo, hi]; def when absent. */
int api_get_int(const json_t *obj, const char *key, int def, int lo, int hi, api_path *p, int *out,
		api_error *err);
/* A string field of at most maxlen bytes; def when absent (NULL def: required). The result
 * is borrowed from obj or def. */
int api_get_string(const json_t *obj, const char *key, const char *def, size_t maxlen, api_path *p,
		   const char **out, api_error *err);

/* ---- The parsed model (model.c) ----------------------------------------------------- */
typedef struct {
	eng_model m;		   /* arrays below, borrowed by m */
	eng_section *sections;	   /* owned */
	eng_component *components; /* owned */
	json_t *canonical;	   /* new reference: the model in canonical form */
	/* model.well.survey (torsional.stick_slip): stations top to bottom, SI (m, rad);
	 * survey.n == 0 when the model has no well. Arrays owned, borrowed by survey. */
	eng_survey survey;
	double *well_md, *well_inc, *well_azi; /* well_azi NULL: a planar survey */
} api_model;

/* Parses and validates the model object v (DESIGN 5.2) at path p ("model"). Values are SI,
 * rounded to canonical digits. On success 0 and *out filled (api_model_free); on failure -1,
 * *err filled and *out empty. */
int api_model_parse(const json_t *v, api_path *p, api_model *out, api_error *err);
void api_model_free(api_model *m);

struct api_param; /* params.h */

/* ---- The job-kind table (kinds.c): one row per kind -------------------------------- */
enum {
	API_KIND_NO_MODEL = 1u << 0,	   /* the kind takes no model ("model" is an unknown field) */
	API_KIND_MODEL_OPTIONAL = 1u << 1, /* "model" may be absent or null (then NULL is passed) */
	API_KIND_UPLOADS = 1u << 2,	   /* the kind reads uploaded logs (params.upload): its run
					      needs api_run_ctx.uploads_dir */
	API_KIND_WELL = 1u << 3		   /* the kind honours model.well; for every other kind
					      api_job_run lists "model.well" in the result's "ignored" */
};

/* What a kind's run is given besides its canonical params: one struct for every kind, so
 * that a kind reading uploads has the same signature as one that does not. */
typedef struct {
	const api_model *model;	 /* NULL for API_KIND_NO_MODEL, and an optional model not given */
	const char *uploads_dir; /* folder of uploaded logs named by their id; never NULL for an
				    API_KIND_UPLOADS kind (api_job_run refuses the job first) */
	const eng_control *ctl;	 /* cancel flag, deadline, progress; may be NULL */
} api_run_ctx;

/* A row of the kind table. The member order is the table's column order: kinds.c writes
 * its rows positionally, one line each, so add new members at the end. */
typedef struct api_kind {
	const char *name;
	const char *summary;
	/* The params of the kind (params.h): their JSON Schema for /api/v1/kinds is generated
	 * from these rows. NULL for a kind whose params are read by hand; then params_schema
	 * is its schema text. */
	const struct api_param *params;
	const char *params_schema; /* JSON Schema (text) of "params", when params is NULL */
	const char *example;	   /* an example request (text) */
	unsigned flags;
	/* Validates params (raw user JSON, may be NULL when absent) against the model (NULL for
	 * API_KIND_NO_MODEL kinds, and when an API_KIND_MODEL_OPTIONAL kind got none) and returns in *canon a
	 * new canonical params object: SI numbers, defaults filled. 0, or -1 with err (paths under "params").
	 */
	int (*normalise)(const struct api_kind *k, const api_model *model, const json_t *params,
			 json_t **canon, api_error *err);
	/* Runs the job from canonical params; *result: new JSON object. 0, or -1 with err. */
	int (*run)(const struct api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
		   api_error *err);
	/* For kinds that read uploaded logs: checks, before the job is queued, what can be seen
	 * from the log's head (the columns named exist, the log is long enough). 0, or -1 with a
	 * 422 err at a params path. NULL: only the upload's existence is checked. */
	int (*check_upload)(const struct api_kind *k, const json_t *canon, const char *uploads_dir,
			    api_error *err);
	/* The tabular part of a result into b; 0, or -1 with err. NULL: the kind has no table. */
	int (*csv)(const struct api_kind *k, const json_t *result, api_buf *b, api_error *err);
	/* Estimated work in seconds on one core from the canonical params. */
	double (*cost)(const struct api_kind *k, const api_model *model, const json_t *canon);
	/* The few numbers of a result a batch's CSV summary shows (api.h api_headline), ended
	 * by a row whose column is NULL. */
	const api_headline *headlines;
	const void *data; /* the kind's own constant data (e.g. which field a modal kind solves) */
} api_kind;

/* The row of a kind, or NULL. */
const api_kind *api_kind_find(const char *name);
/* The names of all kinds, comma separated, for messages. Static string. */
const char *api_kind_names(void);

/* Maps an engine status to an api_error (cancelled, timeout, engine_error). */
void api_error_engine(api_error *err, int status, const char *what);

#endif
