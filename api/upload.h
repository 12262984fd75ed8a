/* api/upload.h: what the kinds reading uploaded logs share (identify.surface, identify.whirl,
 * and the pre-queue check of api_job_check_uploads): the upload id of params, the log's file
 * in the uploads folder, the one message for an id that names no log, and the column store
 * (typed binary columns written once at upload, read by jobs without parsing text). The
 * column store's functions are also called by server/uploads.c (declared in api.h). */
#ifndef API_UPLOAD_H
#define API_UPLOAD_H

#include <stddef.h>
#include <stdio.h>

#include "api_int.h"
#include "logfile.h"

/* ---- The column store's caps (they belong with api/limits.h, kept here by ownership) ---- */
/* Bytes of one block of rows (ncols arrays of the block's rows): the writer's only buffer and
 * the reader's unit of I/O; 1 MiB keeps an upload's memory flat and a read at ~70 preads for
 * a 10^6-row, 9-channel log. */
#define API_COLS_BLOCK_BYTES (1u << 20)

/* params.upload (required): an upload id, letters, digits, '-', '_' and '.', not starting
 * with a dot, at most API_MAX_UPLOAD_ID_CHARS: it names a file in the uploads folder, never
 * a path. *id is borrowed from params. 0, or -1 with a 422 at params.upload. */
int api_upload_id_read(const json_t *params, api_path *p, const char **id, api_error *err);

/* The log of upload id under uploads_dir into file[n]; it must exist as a regular file.
 * 0, or -1 with err: 422 invalid_value at params.upload (no such upload), 500 when the
 * path does not fit. */
int api_upload_file(const char *uploads_dir, const char *id, char *file, size_t n, api_error *err);

/* Fills err with the 422 of an id that names no readable uploaded log. */
void api_upload_missing(api_error *err, const char *id);

/* The column file beside the log file `file` (file + API_COLS_SUFFIX). */
#define API_COLS_SUFFIX API_UPLOAD_COLS_SUFFIX

/* As api_log_read_columns (same arguments, errors and ownership) on the log file `file` of an
 * upload, read from its column file (file.cols) when it is valid: header, size and its UMAC
 * check over every byte (a full read) agree. A missing, truncated or corrupted column file
 * is rebuilt from the log (written to a temporary name and renamed: any number of readers
 * may race), then read; a log that no longer parses is its 422. head_rows > 0: only the
 * first head_rows rows are read and the check is left to the full read (api_log_read_head's
 * contract). Thread safety: reentrant; several processes may read and rebuild at once. */
int api_upload_read_columns(const char *file, int ncols, const char *const *names, const char *const *paths,
			    size_t max_rows, size_t head_rows, double **data, size_t *nrows, api_log_info *info,
			    api_error *err);

#endif
