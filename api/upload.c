/* api/upload.c: the upload id of a request and the log file it names (upload.h), written
 * once for every kind that reads uploads. */
#include "upload.h"

#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

int api_upload_id_read(const json_t *params, api_path *p, const char **id, api_error *err)
{
	if (api_get_string(params, "upload", NULL, API_MAX_UPLOAD_ID_CHARS, p, id, err) != 0)
		return -1;
	/* The id names a file in the uploads directory: no separators, no leading dot. */
	const char *s = *id;
	int ok = s[0] != '\0' && s[0] != '.';
	for (const char *q = s; *q && ok; q++)
		ok = (*q >= 'a' && *q <= 'z') || (*q >= 'A' && *q <= 'Z') || (*q >= '0' && *q <= '9') ||
		     *q == '-' || *q == '_' || *q == '.';
	if (!ok) {
		api_error_set(err, 422, "invalid_value", "params.upload",
			      "params.upload must be an upload id (letters, digits, '-', '_', '.')");
		return -1;
	}
	return 0;
}

void api_upload_missing(api_error *err, const char *id)
{
	api_error_set(err, 422, "invalid_value", "params.upload",
		      "params.upload: no uploaded log has the id \"%s\" (no such upload, or it cannot be "
		      "read); POST the log to /api/v1/uploads and give the id it answers",
		      id ? id : "");
}

int api_upload_file(const char *uploads_dir, const char *id, char *file, size_t n, api_error *err)
{
	struct stat sb;
	int w = snprintf(file, n, "%s/%s", uploads_dir ? uploads_dir : "", id ? id : "");
	if (!uploads_dir || !id || w < 0 || (size_t)w >= n) {
		api_error_set(err, 500, "engine_error", "",
			      "the uploads folder's path is too long (or not given)");
		return -1;
	}
	if (stat(file, &sb) != 0 || !S_ISREG(sb.st_mode)) {
		api_upload_missing(err, id);
		return -1;
	}
	return 0;
}
