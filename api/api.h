/* api/api.h: the JSON side of drilldyn: job requests to engine calls and results back.
 * The server sees only this header of api/: it hands raw request bodies in, gets canonical
 * requests, cache keys and result JSON text out. No HTTP or SQLite here (DESIGN 2).
 *
 * Thread safety: every function is reentrant; no global mutable state except the kind
 * table (const) and a lazily built /kinds document guarded by pthread_once. */
#ifndef API_H
#define API_H

#include <jansson.h>
#include <stddef.h>
#include <stdio.h>

#include "eng.h"

/* An error for the client: the HTTP status the server should send, a machine code, a
 * sentence a drilling engineer understands, and the path of the offending field. */
typedef struct {
	int http_status; /* 400 malformed JSON, 413 too large, 415, 422 invalid values, 500 */
	char code[48];   /* "invalid_json", "unknown_field", "invalid_value", "missing_field",
	                    "unknown_kind", "unknown_unit", "wrong_dimension", "limit_exceeded",
	                    "too_costly", "engine_error", "cancelled", "timeout" */
	char message[512];
	char path[256]; /* "model.sections[2].outer_diameter"; "" when the whole request */
} api_error;

/* A validated job request. */
typedef struct {
	char kind[48];
	char *canonical;    /* canonical JSON of {"kind","model","params"}: SI numbers rounded to
	                       12 significant digits, defaults filled, keys sorted, compact */
	char cache_key[65]; /* lowercase hex SHA-256 of canonical + "\n" + engine version */
	char *label;        /* the request's label, or NULL; not part of the cache key */
	double cost;        /* estimated work in seconds on one core (for admission) */
} api_job_spec;

/* Parses and validates a job request body (JSON bytes, need not be NUL-terminated).
 * On success returns 0 and fills *out (caller frees with api_job_spec_free).
 * On failure returns -1 and fills *err; *out is left empty. */
int api_job_prepare(const char *body, size_t len, api_job_spec *out, api_error *err);
void api_job_spec_free(api_job_spec *s);

/* Runs a job from its canonical request (as produced by api_job_prepare).
 * uploads_dir: where uploaded logs live (files named by their id), for identify.* kinds.
 * ctl: cancel flag, deadline and progress for the engine (may be NULL).
 * On success returns 0 and *result_json is a new NUL-terminated string (caller frees with
 * free()). On failure returns -1 and fills *err (code "engine_error", "cancelled",
 * "timeout", or "invalid_value" for what only shows at run time). */
int api_job_run(const char *canonical, const char *uploads_dir, const eng_control *ctl,
		char **result_json, api_error *err);

/* Before a job is queued: the uploads its request names (params.upload) exist under
 * uploads_dir, and what the log's head shows fits the request (the channels named are
 * columns of the log, it is long enough). Reads at most the head of a log.
 * Returns 0, or -1 with *err (422 "invalid_value" at params.upload or the channel's path). */
int api_job_check_uploads(const api_job_spec *spec, const char *uploads_dir, api_error *err);

/* The tabular parts of a result as CSV (header line, then rows). *csv: new string, caller
 * frees. Returns 0, or -1 with *err (422 "no_table" when the kind has no table). */
int api_result_csv(const char *kind, const char *result_json, char **csv, api_error *err);

/* A headline of a batch's CSV summary (server/batch.c): one number (or word) taken from a
 * job's result JSON, declared by the kind's row. */
typedef enum {
	API_HEADLINE_VALUE,  /* the value at path */
	API_HEADLINE_LEN,    /* the length of the array at path */
	API_HEADLINE_MAXABS, /* the largest |x| of the array at path */
	API_HEADLINE_ARGMAX  /* the entry of the array at path where the array at path2 peaks */
} api_headline_op;

typedef struct {
	const char *column; /* CSV column and key of the headline object; NULL ends a list */
	const char *path;   /* into the result: "modes[0].frequency_hz" */
	api_headline_op op;
	const char *path2; /* API_HEADLINE_ARGMAX: the array whose largest |y| picks the entry */
} api_headline;

/* The name of the i-th kind in table order (the order of /api/v1/kinds), or NULL past the
 * last. Static strings; reentrant. */
const char *api_kind_at(size_t i);

/* The headlines of a kind: a borrowed static list ended by a row whose column is NULL, or
 * NULL for an unknown kind. Reentrant. */
const api_headline *api_kind_headlines(const char *kind);

/* GET /api/v1/units: {"units":[{"dimension","name","factor","offset"?}...],
 * "dimensions":[{"dimension","description","si"}...]}, generated from the one unit table
 * of api/units.c: a value v in unit `name` is v * factor + offset in SI (offset, present
 * only when not 0). "dimension" is a machine name ("length", "rotational_stiffness"); a
 * bare JSON number of that dimension means its "si" unit. Unit names are matched after
 * normalisation (a space means '*', '^' is dropped), as api_unit_lookup does. New reference (caller
 * json_decref's), NULL on memory failure. Reentrant. */
json_t *api_units_table(void);

/* GET /api/v1/kinds: {"kinds":[{"kind","summary","params_schema","example"}...]}.
 * Returns a borrowed, static string built once. */
const char *api_kinds_json(void);

/* GET /api/v1/openapi.json: the OpenAPI 3.1 document, generated once from the kind table
 * (params schemas) and each kind's declared result schema (api/openapi.c). Borrowed static
 * string ("{}" if building it ran out of memory). */
const char *api_openapi_json(void);
/* The declared JSON Schema text of a kind's result, or NULL. Static string. */
const char *api_kind_result_schema(const char *kind);

/* Inspects an uploaded log (CSV or LAS 2.0, DESIGN 5.6) by streaming it, never whole in
 * memory. On success returns 0 and *info_json is a new string
 * {"format":"csv"|"las","columns":[{"name","unit"}...],"rows":N}; on failure -1 with *err
 * (422 "invalid_log", the message naming the line and the column). */
int api_log_inspect(const char *path, char **info_json, api_error *err);

/* api_log_inspect of the log read from `log` (taken: closed before returning; any stream,
 * e.g. one following an upload as it arrives; size_hint its size when known, else 0) that
 * also writes the upload's column store to out_fd (api/upload.c: typed binary columns; the
 * file is truncated first; the caller closes it and names it <log file>API_UPLOAD_COLS_SUFFIX;
 * not fsynced: it is derived from the log, and a torn one fails its check and is rebuilt).
 * id: the upload id, read once the log has been read to its end (so a caller hashing the
 * bytes as they arrive may fill it then), recorded in the column file with the size and
 * modification time of the file at log_path (the log's file, stat'ed at the end; a log
 * replaced under the same name is then read again, not its old columns). 0 with *info_json as
 * api_log_inspect; -1 with err as api_log_inspect, or 500 io_error. */
#define API_UPLOAD_COLS_SUFFIX ".cols" /* the column file beside a log: <id>.cols */
int api_upload_columns_build(FILE *log, size_t size_hint, const char *id, const char *log_path, int out_fd,
			     char **info_json, api_error *err);

/* Engine and API version that enters every cache key. Static string. */
const char *api_version(void);

/* Deepest nesting of arrays and objects in JSON text (brackets outside strings), counted
 * before parsing so that a deep body is refused without recursion. Any bytes; reentrant. */
int api_json_depth(const char *s, size_t len);

/* Fills err (helper for every layer): printf-style message. */
void api_error_set(api_error *err, int http_status, const char *code, const char *path,
		   const char *fmt, ...) __attribute__((format(printf, 5, 6)));

/* JSON error body {"error":{"code","message","path"?}}: new string, caller frees. */
char *api_error_json(const api_error *err);

#endif
