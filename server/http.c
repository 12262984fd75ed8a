/* server/http.c: the libmicrohttpd daemon: routing of the public contract (DESIGN 5.3),
 * bodies with caps, streamed uploads, the job envelope, errors and security headers.
 * No solving here: a request is validated by api/, committed by the store and answered.
 *
 * Decisions where DESIGN is silent:
 * - "cached" describes the answer: true when POST found an identical queued, running or
 *   succeeded job (same api cache key); GET always says false. A failed or cancelled job
 *   is not a cache hit: the same request again makes a new job.
 * - ?wait=S (0 <= S <= 60, fractions allowed) also works on GET /api/v1/jobs/{id}. The
 *   connection is suspended (MHD suspend/resume), never parked on an HTTP thread.
 * - GET /api/v1/jobs answers {"jobs":[...], "next": id | null}; pass next as before= for
 *   the following (older) page.
 * - Upload ids are the lowercase hex SHA-256 of the bytes; a repeat is 200 (201 when new).
 * - Query parameters that make no sense are 400 bad_request with error.path naming them;
 *   422 stays for invalid values inside the request body (api/). */
#include "srv.h"

#include <errno.h>
#include <fcntl.h>
#include <jansson.h>
#include <math.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <microhttpd.h>
#include <netdb.h>
#include <nettle/sha2.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/random.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

/* Seconds a stopping server gives requests in flight to finish their answers. */
#define HTTP_STOP_GRACE_S 3.0

struct srv_http {
	struct MHD_Daemon *d;
	const srv_config *cfg;
	store *st;
	srv_workers *ws;
	srv_waiters *waiters;
	char uploads_dir[SRV_MAX_FSPATH + 16];
	volatile int draining;
	atomic_int active; /* requests between their first call and their completion */
};

enum {
	R_NOTFOUND,
	R_JOBS,   /* /api/v1/jobs */
	R_JOB,    /* /api/v1/jobs/{id} */
	R_RESULT, /* /api/v1/jobs/{id}/result */
	R_UPLOADS,
	R_KINDS,
	R_HEALTH,
	R_STATIC
};

enum { P_BODY, P_DONE, P_WAITING };

/* One request (MHD's con_cls). */
typedef struct {
	srv_http *h;
	double t0;
	char method[16];
	char path[SRV_MAX_PATH + 1];
	char id[40];
	int route;
	int phase;
	int status; /* the HTTP status sent, for the log */
	/* JSON body */
	char *body;
	size_t len, cap;
	int too_large;
	size_t drained;
	/* upload */
	int up_fd;
	char up_tmp[SRV_MAX_FSPATH + 64];
	struct sha256_ctx up_sha;
	unsigned long long up_size;
	int up_error;
	/* ?wait */
	srv_waiter waiter;
	int wait_status;
	int wait_cached;
} req;

/* ---- Responses ------------------------------------------------------------------------ */

static void http_headers(struct MHD_Response *r, const char *content_type, int api)
{
	MHD_add_response_header(r, "Content-Type", content_type);
	MHD_add_response_header(r, "X-Content-Type-Options", "nosniff");
	MHD_add_response_header(r, "X-Frame-Options", "DENY");
	MHD_add_response_header(r, "Referrer-Policy", "no-referrer");
	MHD_add_response_header(r, "Content-Security-Policy",
				"default-src 'self'; script-src 'self'; style-src 'self'; "
				"img-src 'self' data:; connect-src 'self'; object-src 'none'; "
				"base-uri 'none'; form-action 'self'; frame-ancestors 'none'");
	MHD_add_response_header(r, "Cache-Control", api ? "no-store" : "no-cache");
}

/* Sends body (taking ownership when mode is MHD_RESPMEM_MUST_FREE). */
static enum MHD_Result http_send(struct MHD_Connection *c, req *q, int status,
				 const char *content_type, char *body, size_t len,
				 enum MHD_ResponseMemoryMode mode, const char *allow)
{
	struct MHD_Response *r = MHD_create_response_from_buffer(len, body, mode);
	if (!r) {
		if (mode == MHD_RESPMEM_MUST_FREE)
			free(body);
		return MHD_NO;
	}
	http_headers(r, content_type, q->route != R_STATIC);
	if (allow)
		MHD_add_response_header(r, "Allow", allow);
	enum MHD_Result ret = MHD_queue_response(c, (unsigned)status, r);
	MHD_destroy_response(r);
	q->status = status;
	q->phase = P_DONE;
	return ret;
}

static enum MHD_Result http_json(struct MHD_Connection *c, req *q, int status, char *json)
{
	static const char oom[] = "{\"error\":{\"code\":\"out_of_memory\",\"message\":"
				  "\"out of memory\"}}";
	if (!json)
		return http_send(c, q, 500, "application/json", (char *)oom, sizeof oom - 1,
				 MHD_RESPMEM_PERSISTENT, NULL);
	return http_send(c, q, status, "application/json", json, strlen(json),
			 MHD_RESPMEM_MUST_FREE, NULL);
}

static enum MHD_Result http_jsonv(struct MHD_Connection *c, req *q, int status, json_t *v)
{
	char *s = v ? json_dumps(v, JSON_COMPACT) : NULL;
	json_decref(v);
	return http_json(c, q, status, s);
}

/* Every 4xx/5xx: {"error":{"code","message","path"?}}, the status from the one table. */
static enum MHD_Result http_error(struct MHD_Connection *c, req *q, const api_error *err,
				  const char *allow)
{
	int status = srv_http_status(err->code, err->http_status >= 400 ? err->http_status : 500);
	char *s = api_error_json(err);
	if (!s)
		return http_json(c, q, 500, NULL);
	return http_send(c, q, status, "application/json", s, strlen(s), MHD_RESPMEM_MUST_FREE,
			 allow);
}

static enum MHD_Result http_fail(struct MHD_Connection *c, req *q, const char *code,
				 const char *path, const char *msg)
{
	api_error err;
	srv_error(&err, code, path, "%s", msg);
	return http_error(c, q, &err, NULL);
}

/* ---- The job envelope ----------------------------------------------------------------- */

static json_t *http_time(long long ms)
{
	char buf[40];
	if (ms <= 0)
		return json_null();
	srv_iso8601(ms, buf, sizeof buf);
	return json_string(buf);
}

static json_t *http_job_json(const store_job *j, int cached)
{
	char self[80], result[96];
	snprintf(self, sizeof self, "/api/v1/jobs/%s", j->id);
	snprintf(result, sizeof result, "/api/v1/jobs/%s/result", j->id);
	json_t *o = json_pack("{s:s, s:s, s:s, s:f, s:b, s:o, s:o, s:o, s:i, s:{s:s, s:s}}", "id",
			      j->id, "kind", j->kind, "status", store_state_name(j->state),
			      "progress", j->state == JOB_SUCCEEDED ? 1.0 : j->progress, "cached",
			      cached, "created_at", http_time(j->created_ms), "started_at",
			      http_time(j->started_ms), "finished_at", http_time(j->finished_ms),
			      "attempts", j->attempts, "links", "self", self, "result", result);
	if (!o)
		return NULL;
	if (j->label)
		json_object_set_new(o, "label", json_string(j->label));
	if (j->error_code[0] && (j->state == JOB_FAILED || j->state == JOB_CANCELLED))
		json_object_set_new(o, "error",
				    json_pack("{s:s, s:s}", "code", j->error_code, "message",
					      j->error_message ? j->error_message : ""));
	return o;
}

/* ---- Routing ---------------------------------------------------------------------------- */

static int http_valid_id(const char *s, size_t n)
{
	if (n == 0 || n >= 40)
		return 0;
	for (size_t i = 0; i < n; i++)
		if (!((s[i] >= 'a' && s[i] <= 'z') || (s[i] >= '0' && s[i] <= '9')))
			return 0;
	return 1;
}

static int http_route(req *q, const char *url)
{
	static const char jobs[] = "/api/v1/jobs";
	size_t jl = sizeof jobs - 1;
	if (strcmp(url, jobs) == 0)
		return R_JOBS;
	if (strncmp(url, jobs, jl) == 0 && url[jl] == '/') {
		const char *id = url + jl + 1;
		const char *slash = strchr(id, '/');
		size_t n = slash ? (size_t)(slash - id) : strlen(id);
		if (!http_valid_id(id, n))
			return R_NOTFOUND;
		memcpy(q->id, id, n);
		q->id[n] = '\0';
		if (!slash)
			return R_JOB;
		return strcmp(slash, "/result") == 0 ? R_RESULT : R_NOTFOUND;
	}
	if (strcmp(url, "/api/v1/uploads") == 0)
		return R_UPLOADS;
	if (strcmp(url, "/api/v1/kinds") == 0)
		return R_KINDS;
	if (strcmp(url, "/api/v1/health") == 0)
		return R_HEALTH;
	if (srv_static_find(url))
		return R_STATIC;
	return R_NOTFOUND;
}

/* The methods a route answers, for 405's Allow header; NULL for 404 routes. */
static const char *http_allowed(int route)
{
	switch (route) {
	case R_JOBS: return "GET, HEAD, POST";
	case R_JOB: return "GET, HEAD, DELETE";
	case R_UPLOADS: return "POST";
	case R_RESULT:
	case R_KINDS:
	case R_HEALTH:
	case R_STATIC: return "GET, HEAD";
	default: return NULL;
	}
}

static int http_method_ok(const char *allow, const char *method)
{
	size_t n = strlen(method);
	for (const char *p = allow; (p = strstr(p, method)) != NULL; p += n)
		if ((p == allow || p[-1] == ' ') && (p[n] == ',' || p[n] == '\0'))
			return 1;
	return 0;
}

/* application/json (any parameters) or no Content-Type at all. */
static int http_json_type(struct MHD_Connection *c)
{
	const char *ct = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Content-Type");
	if (!ct)
		return 1;
	while (*ct == ' ')
		ct++;
	size_t n = strcspn(ct, "; ");
	return n == 16 && strncasecmp(ct, "application/json", 16) == 0;
}

/* Logs are raw bytes: CSV, LAS or a generic type; forms and JSON are refused. */
static int http_upload_type(struct MHD_Connection *c)
{
	static const char *const ok[] = {"text/csv", "text/plain", "application/octet-stream",
					 "application/vnd.las", "application/x-las", "text/x-las"};
	const char *ct = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Content-Type");
	if (!ct)
		return 1;
	while (*ct == ' ')
		ct++;
	size_t n = strcspn(ct, "; ");
	for (size_t i = 0; i < sizeof ok / sizeof ok[0]; i++)
		if (strlen(ok[i]) == n && strncasecmp(ct, ok[i], n) == 0)
			return 1;
	return 0;
}

/* Content-Length over cap (a missing or chunked one is checked while reading). */
static int http_declared_over(struct MHD_Connection *c, unsigned long long cap)
{
	const char *cl = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Content-Length");
	if (!cl)
		return 0;
	char *end = NULL;
	errno = 0;
	unsigned long long v = strtoull(cl, &end, 10);
	return errno == ERANGE || (end != cl && v > cap);
}

/* A query number in [lo, hi]; 0 when absent, 1 when set, -1 when malformed. */
static int http_query_num(struct MHD_Connection *c, const char *name, double lo, double hi,
			  double *out)
{
	const char *s = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, name);
	if (!s)
		return 0;
	char *end = NULL;
	errno = 0;
	double v = strtod(s, &end);
	if (errno || end == s || *end != '\0' || !isfinite(v) || v < lo || v > hi)
		return -1;
	*out = v;
	return 1;
}

/* ---- Handlers ------------------------------------------------------------------------- */

typedef struct {
	srv_http *h;
	const char *id;
} final_check;

static int http_job_is_final(void *ctx)
{
	final_check *f = ctx;
	store_job j;
	if (store_job_get(f->h->st, f->id, &j) != STORE_OK)
		return 1;
	int fin = store_state_final(j.state);
	store_job_clear(&j);
	return fin;
}

/* Answers with the job, or suspends the connection while it runs when wait_s > 0. */
static enum MHD_Result http_answer_job(struct MHD_Connection *c, req *q, const char *id,
				       int status, int cached, double wait_s)
{
	store_job j;
	api_error err;
	if (wait_s > 0) {
		final_check f = {q->h, id};
		q->wait_status = status;
		q->wait_cached = cached;
		if (srv_waiters_suspend(q->h->waiters, &q->waiter, c, id, srv_mono() + wait_s,
					http_job_is_final, &f)) {
			q->phase = P_WAITING;
			return MHD_YES;
		}
	}
	int rc = store_job_get(q->h->st, id, &j);
	if (rc != STORE_OK) {
		srv_store_error(&err, rc, "job");
		return http_error(c, q, &err, NULL);
	}
	enum MHD_Result ret = http_jsonv(c, q, status, http_job_json(&j, cached));
	store_job_clear(&j);
	return ret;
}

static enum MHD_Result http_submit(struct MHD_Connection *c, req *q)
{
	srv_http *h = q->h;
	api_job_spec spec;
	api_error err;
	store_job j;
	int existing = 0;
	double wait_s = 0;
	enum MHD_Result ret;

	memset(&spec, 0, sizeof spec);
	if (http_query_num(c, "wait", 0, SRV_MAX_WAIT_S, &wait_s) < 0)
		return http_fail(c, q, "bad_request", "wait",
				 "wait must be a number of seconds from 0 to 60");
	if (h->draining)
		return http_fail(c, q, "shutting_down", NULL,
				 "the server is shutting down and accepts no new jobs");
	if (api_job_prepare(q->body ? q->body : "", q->len, &spec, &err) != 0)
		return http_error(c, q, &err, NULL);
	int rc = store_job_submit(h->st, spec.kind, spec.cache_key, spec.canonical, spec.label,
				  h->cfg->queue_max, &j, &existing);
	if (rc != STORE_OK) {
		srv_store_error(&err, rc, "cannot queue the job");
		if (rc == STORE_EFULL)
			snprintf(err.message, sizeof err.message,
				 "the job queue is full (%d jobs queued); retry later",
				 h->cfg->queue_max);
		ret = http_error(c, q, &err, NULL);
		goto out;
	}
	if (!existing) {
		srv_log("job", "id=%s kind=%s status=queued cost=%.3g", j.id, j.kind, spec.cost);
		srv_workers_wake(h->ws);
	}
	char id[40];
	snprintf(id, sizeof id, "%s", j.id);
	snprintf(q->id, sizeof q->id, "%s", j.id);
	store_job_clear(&j);
	ret = http_answer_job(c, q, id, existing ? 200 : 201, existing, wait_s);
out:
	api_job_spec_free(&spec);
	return ret;
}

static enum MHD_Result http_list(struct MHD_Connection *c, req *q)
{
	double limit = SRV_LIST_DEFAULT;
	const char *kind = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "kind");
	const char *status = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "status");
	const char *before = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "before");
	store_job *jobs = NULL;
	int n = 0;
	int state = -1;
	api_error err;

	if (http_query_num(c, "limit", 1, SRV_LIST_MAX, &limit) < 0 || limit != floor(limit))
		return http_fail(c, q, "bad_request", "limit",
				 "limit must be a whole number from 1 to 500");
	if (kind && kind[0] == '\0')
		kind = NULL;
	if (kind && strlen(kind) >= 48)
		return http_fail(c, q, "bad_request", "kind", "kind is too long");
	if (status && status[0] && (state = store_state_parse(status)) < 0)
		return http_fail(c, q, "bad_request", "status",
				 "status must be one of queued, running, succeeded, failed, "
				 "cancelled");
	if (before && before[0] == '\0')
		before = NULL;
	if (before && !http_valid_id(before, strlen(before)))
		return http_fail(c, q, "bad_request", "before", "before must be a job id");
	/* one more than asked: tells whether a next page exists */
	int rc = store_job_list(q->h->st, kind, state, before, (int)limit + 1, &jobs, &n);
	if (rc == STORE_ENOTFOUND)
		return http_fail(c, q, "bad_request", "before", "before names no job");
	if (rc != STORE_OK) {
		srv_store_error(&err, rc, "cannot list jobs");
		return http_error(c, q, &err, NULL);
	}
	json_t *arr = json_array();
	int shown = n > (int)limit ? (int)limit : n;
	for (int i = 0; arr && i < shown; i++)
		json_array_append_new(arr, http_job_json(&jobs[i], 0));
	json_t *o = json_pack("{s:o, s:o}", "jobs", arr ? arr : json_null(), "next",
			      n > (int)limit ? json_string(jobs[shown - 1].id) : json_null());
	store_job_list_free(jobs, n);
	return http_jsonv(c, q, 200, o);
}

static enum MHD_Result http_result(struct MHD_Connection *c, req *q)
{
	store_job j;
	api_error err;
	char *json = NULL, *csv = NULL;
	enum MHD_Result ret;
	const char *format = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "format");

	if (format && strcmp(format, "json") != 0 && strcmp(format, "csv") != 0)
		return http_fail(c, q, "bad_request", "format", "format must be json or csv");
	int rc = store_job_get(q->h->st, q->id, &j);
	if (rc != STORE_OK) {
		srv_store_error(&err, rc, "job");
		return http_error(c, q, &err, NULL);
	}
	if (j.state != JOB_SUCCEEDED) {
		if (store_state_final(j.state))
			srv_error(&err, "conflict", NULL, "the job %s has no result: it %s (%s)", j.id,
				  j.state == JOB_FAILED ? "failed" : "was cancelled",
				  j.error_message ? j.error_message : j.error_code);
		else
			srv_error(&err, "not_finished", NULL,
				  "the job %s is %s; its result exists once it has succeeded", j.id,
				  store_state_name(j.state));
		ret = http_error(c, q, &err, NULL);
		goto out;
	}
	rc = store_result_get(q->h->st, j.id, &json);
	if (rc != STORE_OK) {
		srv_store_error(&err, rc, "result");
		ret = http_error(c, q, &err, NULL);
		goto out;
	}
	if (format && strcmp(format, "csv") == 0) {
		if (api_result_csv(j.kind, json, &csv, &err) != 0) {
			ret = http_error(c, q, &err, NULL);
			goto out;
		}
		ret = http_send(c, q, 200, "text/csv; charset=utf-8", csv, strlen(csv),
				MHD_RESPMEM_MUST_FREE, NULL);
		csv = NULL;
		goto out;
	}
	ret = http_send(c, q, 200, "application/json", json, strlen(json), MHD_RESPMEM_MUST_FREE,
			NULL);
	json = NULL;
out:
	free(json);
	free(csv);
	store_job_clear(&j);
	return ret;
}

static enum MHD_Result http_cancel(struct MHD_Connection *c, req *q)
{
	api_error err;
	int prev = -1;
	int rc = store_job_cancel(q->h->st, q->id, &prev);
	if (rc == STORE_ECONFLICT) {
		srv_error(&err, "conflict", NULL, "the job %s already %s and cannot be cancelled",
			  q->id, store_state_name(prev));
		return http_error(c, q, &err, NULL);
	}
	if (rc != STORE_OK) {
		srv_store_error(&err, rc, "job");
		return http_error(c, q, &err, NULL);
	}
	if (prev == JOB_RUNNING)
		srv_workers_cancel(q->h->ws, q->id);
	srv_log("job", "id=%s status=cancelled was=%s", q->id, store_state_name(prev));
	srv_waiters_notify(q->h->waiters, q->id);
	return http_answer_job(c, q, q->id, 200, 0, 0);
}

static enum MHD_Result http_health(struct MHD_Connection *c, req *q)
{
	long long n[JOB_NSTATES];
	api_error err;
	int rc = store_counts(q->h->st, n);
	if (rc != STORE_OK) {
		srv_store_error(&err, rc, "health");
		return http_error(c, q, &err, NULL);
	}
	json_t *o = json_pack("{s:s, s:s, s:{s:I, s:I, s:I, s:I, s:I, s:i, s:i, s:i}}", "status",
			      q->h->draining ? "draining" : "ok", "version", api_version(), "queue",
			      "queued", (json_int_t)n[JOB_QUEUED], "running",
			      (json_int_t)n[JOB_RUNNING], "succeeded", (json_int_t)n[JOB_SUCCEEDED],
			      "failed", (json_int_t)n[JOB_FAILED], "cancelled",
			      (json_int_t)n[JOB_CANCELLED], "max_queued", q->h->cfg->queue_max,
			      "workers", q->h->cfg->workers, "running_here",
			      srv_workers_running(q->h->ws));
	return http_jsonv(c, q, 200, o);
}

/* ---- Uploads: streamed to DATA/uploads/tmp-*, hashed on the way, renamed to the hash --- */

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

/* Discards a partial or rejected upload. */
static void http_upload_discard(req *q)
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

static enum MHD_Result http_upload_finish(struct MHD_Connection *c, req *q)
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
		http_upload_discard(q);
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

/* ---- MHD callbacks -------------------------------------------------------------------- */

static enum MHD_Result http_static(struct MHD_Connection *c, req *q)
{
	const srv_static_file *f = srv_static_find(q->path);
	if (!f || !f->data)
		return http_fail(c, q, "not_found", NULL, "no such file");
	return http_send(c, q, 200, f->content_type, f->data, f->len, MHD_RESPMEM_PERSISTENT,
			 NULL);
}

static enum MHD_Result http_dispatch(struct MHD_Connection *c, req *q)
{
	int del = strcmp(q->method, "DELETE") == 0;
	int post = strcmp(q->method, "POST") == 0;
	switch (q->route) {
	case R_JOBS: return post ? http_submit(c, q) : http_list(c, q);
	case R_JOB: {
		double wait_s = 0;
		if (del)
			return http_cancel(c, q);
		if (http_query_num(c, "wait", 0, SRV_MAX_WAIT_S, &wait_s) < 0)
			return http_fail(c, q, "bad_request", "wait",
					 "wait must be a number of seconds from 0 to 60");
		return http_answer_job(c, q, q->id, 200, 0, wait_s);
	}
	case R_RESULT: return http_result(c, q);
	case R_UPLOADS: return http_upload_finish(c, q);
	case R_KINDS: {
		const char *k = api_kinds_json();
		return http_send(c, q, 200, "application/json", (char *)k, strlen(k),
				 MHD_RESPMEM_PERSISTENT, NULL);
	}
	case R_HEALTH: return http_health(c, q);
	case R_STATIC: return http_static(c, q);
	default: return http_fail(c, q, "not_found", NULL, "no such resource");
	}
}

/* First call of a request: route, method, media type and declared size. */
static enum MHD_Result http_begin(struct MHD_Connection *c, req *q)
{
	api_error err;
	if (q->route == R_NOTFOUND)
		return http_fail(c, q, "not_found", NULL, "no such resource");
	const char *allow = http_allowed(q->route);
	if (!http_method_ok(allow, q->method)) {
		srv_error(&err, "method_not_allowed", NULL, "%s is not allowed here; use %s",
			  q->method, allow);
		return http_error(c, q, &err, allow);
	}
	int post = strcmp(q->method, "POST") == 0;
	if (post && q->route == R_JOBS) {
		if (!http_json_type(c))
			return http_fail(c, q, "unsupported_media_type", NULL,
					 "send the job request as application/json");
		if (http_declared_over(c, SRV_MAX_JSON_BODY)) {
			q->too_large = 1;
			srv_error(&err, "too_large", NULL,
				  "the request body is larger than the limit of %u bytes",
				  SRV_MAX_JSON_BODY);
			return http_error(c, q, &err, NULL);
		}
	}
	if (post && q->route == R_UPLOADS) {
		if (!http_upload_type(c))
			return http_fail(c, q, "unsupported_media_type", NULL,
					 "send the log as a raw body (text/csv, text/plain or "
					 "application/octet-stream), not as a form or JSON");
		if (http_declared_over(c, q->h->cfg->upload_max)) {
			srv_error(&err, "too_large", NULL,
				  "the upload is larger than the limit of %llu bytes",
				  q->h->cfg->upload_max);
			return http_error(c, q, &err, NULL);
		}
		if (http_upload_open(q) != 0)
			return http_fail(c, q, "internal", NULL, "cannot store uploads now");
	}
	return MHD_YES;
}

/* Body bytes: JSON into a capped buffer, uploads to the temp file, others drained. */
static enum MHD_Result http_body(req *q, const char *data, size_t n)
{
	if (q->route == R_UPLOADS && strcmp(q->method, "POST") == 0) {
		if (!q->too_large && !q->up_error) {
			if (q->up_size + n > q->h->cfg->upload_max) {
				q->too_large = 1; /* stop storing; drop what was kept */
				if (q->up_fd >= 0)
					close(q->up_fd);
				q->up_fd = -1;
				if (q->up_tmp[0])
					unlink(q->up_tmp);
				q->up_tmp[0] = '\0';
			} else if (http_upload_write(q, data, n) != 0) {
				q->up_error = 1;
			} else {
				q->up_size += n;
				return MHD_YES;
			}
		}
	} else if (q->route == R_JOBS && strcmp(q->method, "POST") == 0 && !q->too_large) {
		if (q->len + n > SRV_MAX_JSON_BODY) {
			q->too_large = 1;
			free(q->body);
			q->body = NULL;
			q->len = q->cap = 0;
		} else {
			if (q->len + n + 1 > q->cap) {
				size_t want = q->cap ? q->cap * 2 : 4096;
				while (want < q->len + n + 1)
					want *= 2;
				if (want > SRV_MAX_JSON_BODY + 1)
					want = SRV_MAX_JSON_BODY + 1;
				char *nb = realloc(q->body, want);
				if (!nb)
					return MHD_NO;
				q->body = nb;
				q->cap = want;
			}
			memcpy(q->body + q->len, data, n);
			q->len += n;
			q->body[q->len] = '\0';
			return MHD_YES;
		}
	}
	/* not stored: drain a little to answer cleanly, then drop the connection */
	q->drained += n;
	return q->drained > SRV_MAX_DRAIN ? MHD_NO : MHD_YES;
}

static enum MHD_Result http_access(void *cls, struct MHD_Connection *c, const char *url,
				   const char *method, const char *version,
				   const char *upload_data, size_t *upload_data_size, void **con_cls)
{
	srv_http *h = cls;
	req *q = *con_cls;
	api_error err;

	if (!q) {
		q = calloc(1, sizeof *q);
		if (!q)
			return MHD_NO;
		q->h = h;
		q->t0 = srv_mono();
		q->up_fd = -1;
		snprintf(q->method, sizeof q->method, "%s", method);
		snprintf(q->path, sizeof q->path, "%s", url);
		q->route = strlen(url) > SRV_MAX_PATH ? R_NOTFOUND : http_route(q, url);
		*con_cls = q;
		atomic_fetch_add(&h->active, 1);
		return http_begin(c, q);
	}
	if (q->phase == P_WAITING) {
		/* resumed: the job ended or the wait ran out */
		q->phase = P_BODY;
		return http_answer_job(c, q, q->id, q->wait_status, q->wait_cached, 0);
	}
	if (q->phase == P_DONE) {
		*upload_data_size = 0; /* an early answer was queued; ignore the rest */
		return MHD_YES;
	}
	if (*upload_data_size > 0) {
		enum MHD_Result r = http_body(q, upload_data, *upload_data_size);
		*upload_data_size = 0;
		return r;
	}
	if (q->too_large && q->route == R_JOBS) {
		srv_error(&err, "too_large", NULL,
			  "the request body is larger than the limit of %u bytes", SRV_MAX_JSON_BODY);
		return http_error(c, q, &err, NULL);
	}
	return http_dispatch(c, q);
}

static void http_completed(void *cls, struct MHD_Connection *c, void **con_cls,
			   enum MHD_RequestTerminationCode toe)
{
	req *q = *con_cls;
	if (!q)
		return;
	http_upload_discard(q); /* a partial upload never survives its request */
	/* MHD has percent-decoded the path: no control bytes or quotes into the log */
	for (unsigned char *p = (unsigned char *)q->path; *p; p++)
		if (*p < 0x20 || *p == 0x7f || *p == '"' || *p == '\\')
			*p = '?';
	for (unsigned char *p = (unsigned char *)q->method; *p; p++)
		if (*p <= 0x20 || *p >= 0x7f || *p == '"')
			*p = '?';
	srv_log("request", "method=%s path=\"%s\" status=%d ms=%.1f%s", q->method, q->path,
		q->status, 1e3 * (srv_mono() - q->t0),
		toe == MHD_REQUEST_TERMINATED_COMPLETED_OK ? "" : " aborted=1");
	atomic_fetch_sub(&q->h->active, 1);
	free(q->body);
	free(q);
	*con_cls = NULL;
}

/* MHD's own messages, as structured log lines like everything else. */
static void http_mhd_log(void *cls, const char *fmt, va_list ap) __attribute__((format(printf, 2, 0)));
static void http_mhd_log(void *cls, const char *fmt, va_list ap)
{
	char msg[512];
	(void)cls;
	vsnprintf(msg, sizeof msg, fmt, ap);
	for (char *p = msg; *p; p++)
		if (*p == '"' || *p == '\n' || *p == '\r')
			*p = *p == '"' ? '\'' : ' ';
	size_t n = strlen(msg);
	while (n > 0 && msg[n - 1] == ' ')
		msg[--n] = '\0';
	srv_log("http", "mhd=\"%s\"", msg);
}

int srv_http_start(srv_http **out, const srv_config *cfg, store *st, srv_workers *ws,
		   srv_waiters *waiters, int *port, char *err, size_t errlen)
{
	int result = -1;
	struct addrinfo hints, *ai = NULL;
	char portstr[16];
	srv_http *h = calloc(1, sizeof *h);

	*out = NULL;
	if (!h) {
		snprintf(err, errlen, "out of memory");
		goto out;
	}
	h->cfg = cfg;
	h->st = st;
	h->ws = ws;
	h->waiters = waiters;
	snprintf(h->uploads_dir, sizeof h->uploads_dir, "%s/uploads", cfg->data_dir);
	memset(&hints, 0, sizeof hints);
	hints.ai_family = AF_UNSPEC;
	hints.ai_socktype = SOCK_STREAM;
	hints.ai_flags = AI_PASSIVE;
	snprintf(portstr, sizeof portstr, "%d", cfg->listen_port);
	int gai = getaddrinfo(cfg->listen_host, portstr, &hints, &ai);
	if (gai != 0 || !ai) {
		snprintf(err, errlen, "cannot resolve %s: %s", cfg->listen_host, gai_strerror(gai));
		goto out;
	}
	unsigned flags = MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_ERROR_LOG |
			 MHD_ALLOW_SUSPEND_RESUME;
	if (MHD_is_feature_supported(MHD_FEATURE_EPOLL) == MHD_YES)
		flags |= MHD_USE_EPOLL;
	if (ai->ai_family == AF_INET6)
		flags |= MHD_USE_IPv6;
	h->d = MHD_start_daemon(
		flags, 0, NULL, NULL, http_access, h, MHD_OPTION_SOCK_ADDR, ai->ai_addr,
		MHD_OPTION_THREAD_POOL_SIZE, (unsigned)SRV_HTTP_THREADS,
		MHD_OPTION_CONNECTION_LIMIT, (unsigned)cfg->connection_limit,
		MHD_OPTION_PER_IP_CONNECTION_LIMIT, (unsigned)cfg->per_ip_limit,
		MHD_OPTION_CONNECTION_TIMEOUT, (unsigned)cfg->connection_timeout_s,
		MHD_OPTION_NOTIFY_COMPLETED, http_completed, h,
		MHD_OPTION_EXTERNAL_LOGGER, http_mhd_log, h, MHD_OPTION_END);
	if (!h->d) {
		snprintf(err, errlen, "cannot listen on %s:%d: %s", cfg->listen_host,
			 cfg->listen_port, strerror(errno));
		goto out;
	}
	const union MHD_DaemonInfo *di = MHD_get_daemon_info(h->d, MHD_DAEMON_INFO_BIND_PORT);
	*port = di ? di->port : cfg->listen_port;
	*out = h;
	h = NULL;
	result = 0;
out:
	if (ai)
		freeaddrinfo(ai);
	if (h) {
		if (h->d)
			MHD_stop_daemon(h->d);
		free(h);
	}
	return result;
}

void srv_http_drain(srv_http *h)
{
	if (h)
		h->draining = 1;
}

void srv_http_stop(srv_http *h)
{
	if (!h)
		return;
	/* no new connections; resume the waiting ones (MHD cannot stop with suspended
	 * connections) and let the requests in flight finish their answers */
	MHD_socket listen_fd = MHD_quiesce_daemon(h->d);
	srv_waiters_resume_all(h->waiters);
	double end = srv_mono() + HTTP_STOP_GRACE_S;
	while (atomic_load(&h->active) > 0 && srv_mono() < end) {
		struct timespec ts = {0, 10 * 1000 * 1000};
		nanosleep(&ts, NULL);
	}
	MHD_stop_daemon(h->d);
	if (listen_fd != MHD_INVALID_SOCKET)
		close(listen_fd);
	free(h);
}
