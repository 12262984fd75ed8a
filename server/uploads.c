/* server/uploads.c: POST /api/v1/uploads: a raw CSV or LAS body streamed to
 * DATA/uploads/tmp-*, hashed on the way, inspected by api/ and renamed to its SHA-256.
 * Upload ids are the lowercase hex SHA-256 of the bytes; a repeat is 200 (201 when new). */
#include "http_int.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

/* Logs are raw bytes: CSV, LAS or a generic type; forms and JSON are refused. */
static int http_upload_type(struct MHD_Connection *c)
{
	static const char *const ok[] = {"text/csv", "text/plain", "application/octet-stream",
					 "application/vnd.las", "application/x-las", "text/x-las"};
	size_t n = 0;
	const char *ct = http_media_type(c, &n);
	if (!ct)
		return 1;
	for (size_t i = 0; i < sizeof ok / sizeof ok[0]; i++)
		if (strlen(ok[i]) == n && strncasecmp(ct, ok[i], n) == 0)
			return 1;
	return 0;
}

static int http_upload_open(req *q)
{
	unsigned char r[8];
	if (getrandom(r, sizeof r, 0) != (ssize_t)sizeof r)
		return -1;
	snprintf(q->up_tmp, sizeof q->up_tmp, "%s/tmp-%02x%02x%02x%02x%02x%02x%02x%02x.part",
		 q->h->uploads_dir, r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7]);
	q->up_fd = open(q->up_tmp, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
	if (q->up_fd < 0) {
		q->up_tmp[0] = '\0';
		return -1;
	}
	sha256_init(&q->up_sha);
	return 0;
}

void http_upload_discard(req *q)
{
	if (q->up_fd >= 0)
		close(q->up_fd);
	q->up_fd = -1;
	if (q->up_tmp[0])
		unlink(q->up_tmp);
	q->up_tmp[0] = '\0';
}

static int http_upload_write(req *q, const char *data, size_t n)
{
	sha256_update(&q->up_sha, n, (const uint8_t *)data);
	while (n > 0) {
		ssize_t w = write(q->up_fd, data, n);
		if (w < 0 && errno == EINTR)
			continue;
		if (w <= 0)
			return -1;
		data += w;
		n -= (size_t)w;
	}
	return 0;
}

enum MHD_Result http_upload_begin(struct MHD_Connection *c, req *q)
{
	api_error err;
	if (!http_upload_type(c))
		return http_fail(c, q, "unsupported_media_type", NULL,
				 "send the log as a raw body (text/csv, text/plain or "
				 "application/octet-stream), not as a form or JSON");
	if (http_declared_over(c, q->h->cfg->upload_max)) {
		srv_error(&err, "too_large", NULL, "the upload is larger than the limit of %llu bytes",
			  q->h->cfg->upload_max);
		return http_error(c, q, &err, NULL);
	}
	if (http_upload_open(q) != 0)
		return http_fail(c, q, "internal", NULL, "cannot store uploads now");
	return MHD_YES;
}

int http_upload_body(req *q, const char *data, size_t n)
{
	if (q->too_large || q->up_error)
		return -1;
	if (q->up_size + n > q->h->cfg->upload_max) {
		q->too_large = 1; /* stop storing; drop what was kept */
		http_upload_discard(q);
		return -1;
	}
	if (http_upload_write(q, data, n) != 0) {
		q->up_error = errno ? errno : EIO;
		/* keep nothing of it: a full disk must not stay full of a part file */
		http_upload_discard(q);
		return -1;
	}
	q->up_size += n;
	return 0;
}

enum MHD_Result http_upload_finish(struct MHD_Connection *c, req *q)
{
	api_error err;
	uint8_t digest[SHA256_DIGEST_SIZE];
	char id[2 * SHA256_DIGEST_SIZE + 1];
	char final[SRV_MAX_FSPATH + 96];
	char *info = NULL;
	json_t *o = NULL;
	enum MHD_Result ret;

	if (q->too_large) {
		http_upload_discard(q);
		srv_error(&err, "too_large", NULL, "the upload is larger than the limit of %llu bytes",
			  q->h->cfg->upload_max);
		return http_error(c, q, &err, NULL);
	}
	if (q->up_error || q->up_fd < 0 || fsync(q->up_fd) != 0) {
		int full = q->up_error == ENOSPC || q->up_error == EFBIG || q->up_error == EDQUOT ||
			   (q->up_error == 0 && (errno == ENOSPC || errno == EDQUOT));
		http_upload_discard(q);
		if (full)
			return http_fail(c, q, "insufficient_storage", NULL,
					 "the server's disk is full; the upload was discarded");
		return http_fail(c, q, "internal", NULL, "the upload could not be stored");
	}
	close(q->up_fd);
	q->up_fd = -1;
	if (q->up_size == 0) {
		http_upload_discard(q);
		return http_fail(c, q, "invalid_log", NULL, "the upload is empty");
	}
	sha256_digest(&q->up_sha, sizeof digest, digest);
	for (size_t i = 0; i < sizeof digest; i++)
		snprintf(id + 2 * i, 3, "%02x", digest[i]);
	if (api_log_inspect(q->up_tmp, &info, &err) != 0) {
		http_upload_discard(q);
		return http_error(c, q, &err, NULL);
	}
	snprintf(final, sizeof final, "%s/%s", q->h->uploads_dir, id);
	struct stat sb;
	int existed = stat(final, &sb) == 0;
	/* same content, same name: replacing an existing copy changes nothing */
	if (rename(q->up_tmp, final) != 0) {
		http_upload_discard(q);
		free(info);
		return http_fail(c, q, "internal", NULL, "the upload could not be stored");
	}
	q->up_tmp[0] = '\0';
	/* a shared store: every node can feed a job from it (streamed in chunks) */
	int prc = store_upload_put(q->h->st, id, final);
	if (prc != STORE_OK) {
		free(info);
		srv_store_error(&err, prc, "the upload could not be stored");
		return http_error(c, q, &err, NULL);
	}
	/* tenancy: the key that sent it owns the upload (content-addressed: each sender) */
	if (q->key_id[0] && (prc = store_owner_add(q->h->st, id, q->key_id)) != STORE_OK) {
		free(info);
		srv_store_error(&err, prc, "the upload could not be recorded");
		return http_error(c, q, &err, NULL);
	}
	json_error_t je;
	o = json_loads(info, JSON_REJECT_DUPLICATES, &je);
	free(info);
	if (!json_is_object(o)) {
		json_decref(o);
		return http_fail(c, q, "internal", NULL, "the log inspection gave no object");
	}
	json_object_set_new(o, "id", json_string(id));
	json_object_set_new(o, "bytes", json_integer((json_int_t)q->up_size));
	srv_log("upload", "id=%s bytes=%llu existed=%d", id, q->up_size, existed);
	ret = http_jsonv(c, q, existed ? 200 : 201, o);
	return ret;
}
