/* api/logfile.h: downhole logs (DESIGN 5.6): CSV and LAS 2.0 parsed by streaming, never whole
 * in memory: the inspection behind uploads (api_log_inspect in api.h) and the column reader
 * the identify.* jobs use. Every malformed file is a 422 "invalid_log" naming line and column.
 *
 * CSV: one header line of column names (a name may carry its unit as "name [unit]"), then rows
 * of numbers, comma separated; lines whose first non-blank character is '#' and blank lines
 * are ignored; CRLF or LF line ends; no quoting (names may be wrapped in double quotes).
 * LAS 2.0: ~V (VERS 2.x, WRAP NO), ~W (NULL value), ~C (curve mnemonics and units, in the
 * order of the data columns), ~P and ~O ignored, ~A last with space or tab separated numbers.
 *
 * Thread safety: reentrant, no global state. */
#ifndef API_LOGFILE_H
#define API_LOGFILE_H

#include <stddef.h>
#include <stdio.h>

#include "api.h"

/* ---- The caps of the log parser (they belong with api/limits.h, kept here by ownership) --- */
/* One line: 1 MiB holds a header of 1000 long column names or a row of 1000 numbers written
 * with 17 digits many times over; a longer "line" is a binary or broken file. */
#define API_LOG_MAX_LINE_BYTES (1u << 20)
/* Columns of one log: LAS files from logging tools carry at most a few hundred curves. */
#define API_LOG_MAX_COLUMNS 1024
/* A column name (a LAS mnemonic is usually 4 to 8 characters) and its unit. */
#define API_LOG_MAX_NAME_CHARS 63
#define API_LOG_MAX_UNIT_CHARS 31
/* Rows the column reader keeps by default: 4e6 rows of 12 channels are 384 MB of doubles in
 * a worker, and 4e6 samples are 66 minutes at 1 kHz, past any whirl test of sec. 7.5. */
#define API_LOG_MAX_ROWS 4000000u
/* Values the reader holds for one job (rows x columns read): 48e6 doubles are 384 MB, what a
 * worker may spend on its log; with 12 channels that is the 4e6 rows above. */
#define API_LOG_MAX_VALUES 48000000u
/* Columns read for one job: 8 contact sensors, 3 accelerometers and time in sec. 7.5; 80
 * covers the engine's 64 sensors with accelerometers and time. */
#define API_LOG_MAX_READ_COLUMNS 80
/* Rows api_log_read_head reads: the check of a job's log before it is queued runs on a
 * connection thread, and 10^5 rows of a dozen channels parse in about 50 ms. */
#define API_LOG_MAX_HEAD_ROWS 100000u

typedef enum { API_LOG_CSV, API_LOG_LAS } api_log_format;

typedef struct {
	char name[API_LOG_MAX_NAME_CHARS + 1];
	char unit[API_LOG_MAX_UNIT_CHARS + 1]; /* "" when the log gives none */
} api_log_column;

typedef struct {
	api_log_format format;
	int ncolumns;
	api_log_column *columns; /* owned: api_log_info_free */
	size_t rows;		 /* data rows */
	int has_null;		 /* LAS: the ~W NULL value is set */
	double null_value;
	size_t nulls; /* LAS: values equal to the NULL value (scan only) */
} api_log_info;

/* Reads the whole file at path once, checking every line and number, and fills *info.
 * 0, or -1 with err: 422 "invalid_log" (the message names the line and the column), 422
 * "limit_exceeded" (a line or column count past the caps), 500 "io_error" (cannot open or
 * read). *info is empty on failure. */
int api_log_scan(const char *path, api_log_info *info, api_error *err);
void api_log_info_free(api_log_info *info);

/* Called with every data row of a scan, converted: row[0..info->ncolumns-1] (a LAS NULL is
 * given as its NULL value); info->rows counts the rows before it. 0 to go on, -1 with err
 * to stop the scan with that error. */
typedef int (*api_log_row_fn)(void *arg, const api_log_info *info, const double *row, api_error *err);

/* api_log_scan of the log read from f (any stream: a file, or one that follows an upload
 * as it arrives); f is taken (closed before returning; NULL: 500 io_error). size_hint: the
 * log's size when f is not a regular file (0: unknown; only a first guess). row: when not
 * NULL, given every data row (the column store of uploads is written from it). */
int api_log_scan_stream(FILE *f, size_t size_hint, api_log_row_fn row, void *arg, api_log_info *info,
			api_error *err);

/* The answer fields of an upload for info: {"format","columns":[{"name","unit"}],"rows"}
 * as compact JSON into *info_json (caller frees). 0, or -1 with a 422 invalid_log (names
 * that are not UTF-8) or out of memory. */
int api_log_info_json(const api_log_info *info, char **info_json, api_error *err);

/* Maps names[0..n-1] (case-insensitive) to the columns of info: slot[j] = i when column j
 * is names[i], -1 when not asked (slot has info->ncolumns entries). 0, or -1 with a 422
 * invalid_value at paths[i] for a name not in the log or named twice. */
int api_log_map_columns(const api_log_info *info, int n, const char *const *names, const char *const *paths,
			int *slot, api_error *err);

/* Reads the columns named names[0..ncols-1] (matched without regard to case; LAS mnemonics
 * are case-insensitive and the header may hold no two names differing only in case) into
 * data[0..ncols-1]: new arrays of *nrows doubles each (caller frees each with free()).
 * paths[i] (may be NULL) is the request field that named column i, for the error path.
 * max_rows: cap on the rows kept (0: API_LOG_MAX_ROWS), lowered to API_LOG_MAX_VALUES / ncols;
 * more rows are 422 "limit_exceeded".
 * Only the chosen columns are converted (api_log_scan checked the rest at upload), but every
 * row's field count is checked. A LAS NULL in a chosen column is 422 "invalid_log" (whirl
 * identification needs complete channels). info: when non-NULL, filled as by api_log_scan
 * (nulls left 0). Errors as api_log_scan, plus 422 "invalid_value" at paths[i] for a name
 * not in the log. On failure every data[i] is NULL. */
int api_log_read_columns(const char *path, int ncols, const char *const *names, const char *const *paths,
			 size_t max_rows, double **data, size_t *nrows, api_log_info *info, api_error *err);

/* The head of a log: as api_log_read_columns, but it reads the header and at most rows data
 * rows (1 <= rows <= API_LOG_MAX_HEAD_ROWS) and leaves the rest of the file unread, so a log
 * shorter than rows is the only way *nrows < rows. Checks the named columns exist (422
 * "invalid_value" at paths[i]) without reading the whole log: what a request about a log
 * needs before it is queued. Errors as api_log_read_columns, for the lines it reads; a file
 * that cannot be opened is 500 "io_error". On failure every data[i] is NULL. */
int api_log_read_head(const char *path, int ncols, const char *const *names, const char *const *paths,
		      size_t rows, double **data, size_t *nrows, api_error *err);

#endif
