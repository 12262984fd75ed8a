/* api/upload.h: what the kinds reading uploaded logs share (identify.surface, identify.whirl,
 * and the pre-queue check of api_job_check_uploads): the upload id of params, the log's file
 * in the uploads folder, and the one message for an id that names no log. Private to api/. */
#ifndef API_UPLOAD_H
#define API_UPLOAD_H

#include <stddef.h>

#include "api_int.h"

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

#endif
