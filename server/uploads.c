/* server/uploads.c: POST /api/v1/uploads: a raw CSV or LAS body streamed to
 * DATA/uploads/tmp-*, hashed on the way, checked by api/ and renamed to its SHA-256.
 * Upload ids are the lowercase hex SHA-256 of the bytes; a repeat is 200 (201 when new).
 *
 * Where the time goes (perf, 159 MB CSV, before this file was pipelined): SHA-256 45 %,
 * the CSV check 33 %, the kernel's copies and everything else the rest. This CPU has no SHA
 * extensions (no sha_ni in /proc/cpuinfo; nettle says "not using sha_ni"), so the hash is
 * GnuTLS's (its AVX2 SHA-256, 1.5x nettle's here; it takes SHA-NI where the CPU has it), and
 * the check runs beside it: a thread per upload parses the part file as it grows (a stream
 * that follows the writer, fopencookie) and writes the column store (api_upload_columns_build),
 * so an upload costs max(hash, parse) instead of their sum. One fsync, of the log, at the end:
 * the column file is derived (a torn one fails its check and is rebuilt from the log). The
 * memory bound: MHD's connection buffer, the parser's line buffer and one column block. */
#include "http_int.h"

#include <errno.h>
#include <fcntl.h>
#include <gnutls/crypto.h>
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

/* ---- The check beside the upload: a thread reads the part file as it is written ------------ */
struct http_upload_pipe {
	pthread_mutex_t lock;
	pthread_cond_t more;		/* written grew, or done/abort was set */
	unsigned long long written;	/* bytes of the part file the parser may read */
	int done, abort, waiting;	/* the body is complete; give up; the parser sleeps */
	int rfd;			/* the parser's own descriptor of the part file */
	unsigned long long off;		/* the parser's position */
	char id[2 * SHA256_DIGEST_SIZE + 1]; /* set before done: recorded in the column file */
	int cfd; /* the column file, unnamed (O_TMPFILE) until the upload is kept */
	const char *log_path; /* the part file (q->up_tmp): its size and time go in the columns */
	pthread_t thread;
	int started;
	gnutls_hash_hd_t sha;
	/* the parser's outcome, read after the join */
	int rc;
	char *info;
	api_error err;
};

/* fopencookie read: waits until the writer has more bytes (or is done: end of file). */
static ssize_t http_pipe_read(void *cookie, char *buf, size_t size)
{
	struct http_upload_pipe *p = cookie;
	pthread_mutex_lock(&p->lock);
	while (p->off >= p->written && !p->done && !p->abort) {
		p->waiting = 1;
		pthread_cond_wait(&p->more, &p->lock);
	}
	p->waiting = 0;
	int abort = p->abort;
	unsigned long long avail = p->written - p->off;
	pthread_mutex_unlock(&p->lock);
	if (abort) {
		errno = ECANCELED;
		return -1;
	}
	size_t n = avail < size ? (size_t)avail : size;
	if (n == 0)
		return 0;
	ssize_t r;
	do
		r = pread(p->rfd, buf, n, (off_t)p->off);
	while (r < 0 && errno == EINTR);
	if (r > 0)
		p->off += (unsigned long long)r;
	return r;
}

static void *http_pipe_main(void *arg)
{
	struct http_upload_pipe *p = arg;
	cookie_io_functions_t io = {.read = http_pipe_read};
	FILE *f = fopencookie(p, "r", io);
	/* the id is read when the header is written, after the end of the log (p->done) */
	p->rc = api_upload_columns_build(f, 0, p->id, p->log_path, p->cfd, &p->info, &p->err);
	return NULL;
}

/* Starts the parser of q's part file: 0, or -1 (nothing started). The column file has no
 * name until the upload is kept (O_TMPFILE): a crash or a refused upload leaves nothing. */
static int http_pipe_start(req *q)
{
	struct http_upload_pipe *p = calloc(1, sizeof *p);
	if (!p)
		return -1;
	pthread_mutex_init(&p->lock, NULL);
	pthread_cond_init(&p->more, NULL);
	p->cfd = open(q->h->uploads_dir, O_TMPFILE | O_RDWR | O_CLOEXEC, 0600);
	p->rfd = open(q->up_tmp, O_RDONLY | O_CLOEXEC);
	p->log_path = q->up_tmp;
	if (p->cfd < 0 || p->rfd < 0 || gnutls_hash_init(&p->sha, GNUTLS_DIG_SHA256) != 0)
		goto fail;
	if (pthread_create(&p->thread, NULL, http_pipe_main, p) != 0) {
		gnutls_hash_deinit(p->sha, NULL);
		goto fail;
	}
	p->started = 1;
	q->up_pipe = p;
	return 0;
fail:
	if (p->rfd >= 0)
		close(p->rfd);
	if (p->cfd >= 0)
		close(p->cfd);
	pthread_cond_destroy(&p->more);
	pthread_mutex_destroy(&p->lock);
	free(p);
	return -1;
}

/* n more bytes of the part file are written: the parser may read them. */
static void http_pipe_grow(struct http_upload_pipe *p, size_t n)
{
	pthread_mutex_lock(&p->lock);
	p->written += n;
	if (p->waiting)
		pthread_cond_signal(&p->more);
	pthread_mutex_unlock(&p->lock);
}

/* Ends the parser (done: the log is complete, id set; else it is told to give up), joins it
 * and frees the pipe unless keep (then the caller reads rc/info/err and frees it). */
static void http_pipe_end(req *q, int done, const char *id)
{
	struct http_upload_pipe *p = q->up_pipe;
	if (!p)
		return;
	pthread_mutex_lock(&p->lock);
	if (done) {
		snprintf(p->id, sizeof p->id, "%s", id);
		p->done = 1;
	} else {
		p->abort = 1;
	}
	pthread_cond_signal(&p->more);
	pthread_mutex_unlock(&p->lock);
	pthread_join(p->thread, NULL);
	p->started = 0;
}

static void http_pipe_free(req *q)
{
	struct http_upload_pipe *p = q->up_pipe;
	if (!p)
		return;
	if (p->started)
		http_pipe_end(q, 0, NULL);
	gnutls_hash_deinit(p->sha, NULL);
	close(p->rfd);
	close(p->cfd); /* its last descriptor: an unnamed column file is gone with it */
	free(p->info);
	pthread_cond_destroy(&p->more);
	pthread_mutex_destroy(&p->lock);
	free(p);
	q->up_pipe = NULL;
}

/* Gives the unnamed column file its name: linked under a temporary name beside it (linkat
 * cannot replace), then renamed over any older copy. 0 or -1. */
static int http_pipe_name_columns(struct http_upload_pipe *p, const char *cols)
{
	char proc[64], tmp[SRV_MAX_FSPATH + 140];
	unsigned char r[8];
	if (getrandom(r, sizeof r, 0) != (ssize_t)sizeof r)
		return -1;
	snprintf(proc, sizeof proc, "/proc/self/fd/%d", p->cfd);
	snprintf(tmp, sizeof tmp, "%s.tmp-%02x%02x%02x%02x%02x%02x%02x%02x", cols, r[0], r[1], r[2],
		 r[3], r[4], r[5], r[6], r[7]);
	if (linkat(AT_FDCWD, proc, AT_FDCWD, tmp, AT_SYMLINK_FOLLOW) != 0)
		return -1;
	if (rename(tmp, cols) != 0) {
		unlink(tmp);
		return -1;
	}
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
	if (http_pipe_start(q) != 0) {
		http_upload_discard(q);
		return -1;
	}
	return 0;
}

void http_upload_discard(req *q)
{
	http_pipe_free(q);
	if (q->up_fd >= 0)
		close(q->up_fd);
	q->up_fd = -1;
	if (q->up_tmp[0])
		unlink(q->up_tmp);
	q->up_tmp[0] = '\0';
}

static int http_upload_write(req *q, const char *data, size_t n)
{
	size_t all = n;
	gnutls_hash(q->up_pipe->sha, data, n);
	while (n > 0) {
		ssize_t w = write(q->up_fd, data, n);
		if (w < 0 && errno == EINTR)
			continue;
		if (w <= 0)
			return -1;
		data += w;
		n -= (size_t)w;
	}
	http_pipe_grow(q->up_pipe, all);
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
	char final[SRV_MAX_FSPATH + 96], cols[SRV_MAX_FSPATH + 104];
	json_t *o = NULL;
	enum MHD_Result ret;

	if (q->too_large) {
		http_upload_discard(q);
		srv_error(&err, "too_large", NULL, "the upload is larger than the limit of %llu bytes",
			  q->h->cfg->upload_max);
		return http_error(c, q, &err, NULL);
	}
	if (q->up_error || q->up_fd < 0 || !q->up_pipe || fsync(q->up_fd) != 0) {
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
	struct http_upload_pipe *p = q->up_pipe;
	gnutls_hash_output(p->sha, digest);
	for (size_t i = 0; i < sizeof digest; i++)
		snprintf(id + 2 * i, 3, "%02x", digest[i]);
	http_pipe_end(q, 1, id); /* the parser reads the rest and writes the columns' header */
	if (p->rc != 0) {
		err = p->err;
		http_upload_discard(q);
		return http_error(c, q, &err, NULL);
	}
	snprintf(final, sizeof final, "%s/%s", q->h->uploads_dir, id);
	snprintf(cols, sizeof cols, "%s%s", final, API_UPLOAD_COLS_SUFFIX);
	struct stat sb;
	int existed = stat(final, &sb) == 0;
	/* same content, same name: replacing an existing copy changes nothing. The columns go
	 * first: a job can name the upload only once the log is there, and finds its columns. */
	if (http_pipe_name_columns(p, cols) != 0 || rename(q->up_tmp, final) != 0) {
		http_upload_discard(q);
		return http_fail(c, q, "internal", NULL, "the upload could not be stored");
	}
	q->up_tmp[0] = '\0';
	char *info = p->info;
	p->info = NULL;
	http_pipe_free(q);
	/* a shared store: every node can feed a job from it (streamed in chunks); the columns
	 * are derived again on another node's first use (api_upload_read_columns) */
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
