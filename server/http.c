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
#include <pthread.h>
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
/* Request latency histogram bounds (s) of /metrics. */
static const double http_lat_bounds[] = {0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10};
#define HTTP_NLAT ((int)(sizeof http_lat_bounds / sizeof http_lat_bounds[0]))
/* Seconds a client is told to wait (Retry-After) after 503 and a quota 429. */
#define HTTP_RETRY_AFTER_S 5

struct srv_http {
	struct MHD_Daemon *d;
	const srv_config *cfg;
	store *st;
	srv_workers *ws;
	srv_waiters *waiters;
	char uploads_dir[SRV_MAX_FSPATH + 16];
	volatile int draining;
	atomic_int active; /* requests between their first call and their completion */
	int auth_on;
	/* per-key token buckets (capacity: a minute's worth) */
	pthread_mutex_t rl_lock;
	struct {
		char id[24];
		double tokens, t;
	} buckets[SRV_MAX_RATE_BUCKETS];
	int nbuckets, next_bucket;
	/* metrics */
	atomic_ullong by_status[600];
	atomic_ullong lat_bucket[HTTP_NLAT + 1];
	atomic_ullong lat_sum_us;
	atomic_ullong cache_hits, jobs_new, batches, batch_cases, auth_failures, rate_limited;
};

enum {
	R_NOTFOUND,
	R_JOBS,   /* /api/v1/jobs */
	R_JOB,    /* /api/v1/jobs/{id} */
	R_RESULT, /* /api/v1/jobs/{id}/result */
	R_UPLOADS,
	R_BATCHES, /* /api/v1/batches */
	R_BATCH,   /* /api/v1/batches/{id} */
	R_KINDS,
	R_HEALTH,
	R_METRICS,
	R_KEYS, /* /api/v1/keys (admin) */
	R_KEY,  /* /api/v1/keys/{id} (admin) */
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
	/* access */
	char key_id[24]; /* "" when no key (auth off) */
	int key_rate, key_max_active;
	int retry_after;  /* Retry-After seconds on the answer, 0: none */
	char origin[SRV_MAX_ORIGIN]; /* an allowed CORS origin to echo, "" */
	int http11;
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
	if (status == 503 && !q->retry_after)
		q->retry_after = HTTP_RETRY_AFTER_S;
	if (q->retry_after > 0) {
		char ra[16];
		snprintf(ra, sizeof ra, "%d", q->retry_after);
		MHD_add_response_header(r, "Retry-After", ra);
	}
	if (status == 401)
		MHD_add_response_header(r, "WWW-Authenticate", "Bearer realm=\"drilldyn\"");
	if (q->origin[0]) {
		MHD_add_response_header(r, "Access-Control-Allow-Origin", q->origin);
		MHD_add_response_header(r, "Vary", "Origin");
	}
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
				    json_pack("{s:s, s:s, s:s?}", "code", j->error_code, "message",
					      j->error_message ? j->error_message : "", "path",
					      j->error_path[0] ? j->error_path : NULL));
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
	static const char batches[] = "/api/v1/batches";
	size_t bl = sizeof batches - 1;
	if (strcmp(url, batches) == 0)
		return R_BATCHES;
	if (strncmp(url, batches, bl) == 0 && url[bl] == '/') {
		const char *id = url + bl + 1;
		size_t n = strlen(id);
		if (!http_valid_id(id, n))
			return R_NOTFOUND;
		memcpy(q->id, id, n);
		q->id[n] = '\0';
		return R_BATCH;
	}
	if (strcmp(url, "/api/v1/uploads") == 0)
		return R_UPLOADS;
	if (strcmp(url, "/api/v1/kinds") == 0)
		return R_KINDS;
	if (strcmp(url, "/api/v1/health") == 0)
		return R_HEALTH;
	if (strcmp(url, "/metrics") == 0)
		return R_METRICS;
	if (strcmp(url, "/api/v1/keys") == 0)
		return R_KEYS;
	if (strncmp(url, "/api/v1/keys/", 13) == 0 && http_valid_id(url + 13, strlen(url + 13))) {
		snprintf(q->id, sizeof q->id, "%s", url + 13);
		return R_KEY;
	}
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
	case R_UPLOADS:
	case R_BATCHES: return "POST";
	case R_KEYS: return "GET, HEAD, POST";
	case R_KEY: return "DELETE";
	case R_BATCH: return "GET, HEAD, DELETE";
	case R_RESULT:
	case R_KINDS:
	case R_HEALTH:
	case R_METRICS:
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

/* The JSON body cap of a route (0: the route takes no JSON body). */
static size_t http_json_cap(const req *q)
{
	if (strcmp(q->method, "POST") != 0)
		return 0;
	return q->route == R_JOBS || q->route == R_KEYS ? SRV_MAX_JSON_BODY
	       : q->route == R_BATCHES ? SRV_MAX_BATCH_BODY : 0;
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

/* ---- Access: API keys, roles, rates, CORS --------------------------------------------------- */

/* The role a request needs: 0 none (dashboard, health, kinds), 1 read, 2 submit. */
static int http_needed_rank(const req *q)
{
	if (q->route == R_STATIC || q->route == R_HEALTH || q->route == R_KINDS)
		return 0;
	if (q->route == R_KEYS || q->route == R_KEY)
		return 3;
	if (strcmp(q->method, "GET") == 0 || strcmp(q->method, "HEAD") == 0)
		return 1;
	return 2;
}

/* Takes a token from the key's bucket; 0, or the seconds to wait. */
static int http_rate_take(srv_http *h, const char *id, int per_min)
{
	int wait = 0;
	double now = srv_mono();
	if (per_min <= 0)
		return 0;
	pthread_mutex_lock(&h->rl_lock);
	int i;
	for (i = 0; i < h->nbuckets && strcmp(h->buckets[i].id, id) != 0; i++)
		;
	if (i == h->nbuckets) {
		if (h->nbuckets < SRV_MAX_RATE_BUCKETS) {
			h->nbuckets++;
		} else {
			i = h->next_bucket; /* reuse, round-robin: a forgotten bucket starts full */
			h->next_bucket = (h->next_bucket + 1) % SRV_MAX_RATE_BUCKETS;
		}
		snprintf(h->buckets[i].id, sizeof h->buckets[i].id, "%s", id);
		h->buckets[i].tokens = per_min;
		h->buckets[i].t = now;
	}
	double tokens = h->buckets[i].tokens + (now - h->buckets[i].t) * per_min / 60.0;
	if (tokens > per_min)
		tokens = per_min;
	h->buckets[i].t = now;
	if (tokens >= 1) {
		h->buckets[i].tokens = tokens - 1;
	} else {
		h->buckets[i].tokens = tokens;
		wait = (int)ceil((1 - tokens) * 60.0 / per_min);
		if (wait < 1)
			wait = 1;
	}
	pthread_mutex_unlock(&h->rl_lock);
	return wait;
}

/* 0 when the request may go on; otherwise an answer was queued (401, 403, 429). */
static int http_authorize(struct MHD_Connection *c, req *q, enum MHD_Result *ret)
{
	srv_http *h = q->h;
	api_error err;
	int need = http_needed_rank(q);
	if (!h->auth_on || need == 0)
		return 0;
	const char *a = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Authorization");
	const char *key = NULL;
	if (a && strncasecmp(a, "Bearer ", 7) == 0)
		key = a + 7;
	if (!key)
		key = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "X-API-Key");
	while (key && *key == ' ')
		key++;
	if (!key || !*key) {
		atomic_fetch_add(&h->auth_failures, 1);
		*ret = http_fail(c, q, "unauthorized", NULL,
				 "this server needs an API key: send Authorization: Bearer <key> "
				 "(an operator creates keys with drilldyn keys create)");
		return -1;
	}
	store_key k;
	char hash[65];
	int rc = STORE_ENOTFOUND;
	if (strlen(key) <= SRV_MAX_KEY_CHARS) {
		srv_key_hash(key, hash);
		rc = store_key_lookup(h->st, hash, &k);
	}
	if (rc != STORE_OK || k.revoked_ms) {
		atomic_fetch_add(&h->auth_failures, 1);
		if (rc != STORE_OK && rc != STORE_ENOTFOUND) {
			srv_store_error(&err, rc, "cannot check the API key");
			*ret = http_error(c, q, &err, NULL);
		} else {
			*ret = http_fail(c, q, "unauthorized", NULL,
					 rc == STORE_OK ? "this API key has been revoked"
							: "this API key is not known here");
		}
		return -1;
	}
	snprintf(q->key_id, sizeof q->key_id, "%s", k.id);
	if (srv_role_rank(k.role) < need) {
		srv_error(&err, "forbidden", NULL, "the key %s has the role %s; this needs %s", k.id,
			  k.role, need >= 3 ? "admin" : need == 2 ? "submit or admin" : "read");
		*ret = http_error(c, q, &err, NULL);
		return -1;
	}
	q->key_rate = k.rate_per_min ? k.rate_per_min : h->cfg->key_rate_per_min;
	q->key_max_active = k.max_active ? k.max_active : h->cfg->key_max_active;
	int wait = http_rate_take(h, k.id, q->key_rate);
	if (wait) {
		atomic_fetch_add(&h->rate_limited, 1);
		q->retry_after = wait;
		srv_error(&err, "rate_limited", NULL,
			  "the key %s is over its rate of %d requests a minute; retry in %d s", k.id,
			  q->key_rate, wait);
		*ret = http_error(c, q, &err, NULL);
		return -1;
	}
	return 0;
}

/* The request's Origin when cors_origins allows it (then answers carry the CORS headers). */
static void http_cors(struct MHD_Connection *c, req *q)
{
	const char *o = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Origin");
	const srv_config *cfg = q->h->cfg;
	for (int i = 0; o && i < cfg->ncors; i++)
		if (strcmp(o, cfg->cors_origins[i]) == 0) {
			snprintf(q->origin, sizeof q->origin, "%s", o);
			return;
		}
}

static enum MHD_Result http_preflight(struct MHD_Connection *c, req *q, const char *allow)
{
	struct MHD_Response *r = MHD_create_response_from_buffer(0, (void *)"", MHD_RESPMEM_PERSISTENT);
	if (!r)
		return MHD_NO;
	http_headers(r, "text/plain", 1);
	MHD_add_response_header(r, "Allow", allow);
	if (q->origin[0]) {
		MHD_add_response_header(r, "Access-Control-Allow-Origin", q->origin);
		MHD_add_response_header(r, "Vary", "Origin");
		MHD_add_response_header(r, "Access-Control-Allow-Methods", allow);
		MHD_add_response_header(r, "Access-Control-Allow-Headers",
					"Content-Type, Authorization, X-API-Key");
		MHD_add_response_header(r, "Access-Control-Max-Age", "600");
	}
	enum MHD_Result ret = MHD_queue_response(c, 204, r);
	MHD_destroy_response(r);
	q->status = 204;
	q->phase = P_DONE;
	return ret;
}

/* ---- Metrics (Prometheus text format 0.0.4) ------------------------------------------------ */

static enum MHD_Result http_metrics(struct MHD_Connection *c, req *q)
{
	srv_http *h = q->h;
	long long n[JOB_NSTATES];
	char *buf = NULL;
	size_t len = 0;
	FILE *f = open_memstream(&buf, &len);
	if (!f)
		return http_json(c, q, 500, NULL);
	fputs("# HELP drilldyn_http_requests_total HTTP requests answered, by status.\n"
	      "# TYPE drilldyn_http_requests_total counter\n", f);
	for (int s = 100; s < 600; s++) {
		unsigned long long v = atomic_load(&h->by_status[s]);
		if (v)
			fprintf(f, "drilldyn_http_requests_total{code=\"%d\"} %llu\n", s, v);
	}
	fputs("# HELP drilldyn_http_request_duration_seconds Time from a request's first byte to "
	      "its answer.\n# TYPE drilldyn_http_request_duration_seconds histogram\n", f);
	unsigned long long cum = 0;
	for (int b = 0; b <= HTTP_NLAT; b++) {
		cum += atomic_load(&h->lat_bucket[b]);
		if (b < HTTP_NLAT)
			fprintf(f, "drilldyn_http_request_duration_seconds_bucket{le=\"%g\"} %llu\n",
				http_lat_bounds[b], cum);
		else
			fprintf(f, "drilldyn_http_request_duration_seconds_bucket{le=\"+Inf\"} %llu\n", cum);
	}
	fprintf(f, "drilldyn_http_request_duration_seconds_sum %.6f\n",
		1e-6 * (double)atomic_load(&h->lat_sum_us));
	fprintf(f, "drilldyn_http_request_duration_seconds_count %llu\n", cum);
	if (store_counts(h->st, n) == STORE_OK) {
		fputs("# HELP drilldyn_jobs Jobs in the store, by state.\n# TYPE drilldyn_jobs gauge\n", f);
		for (int s = 0; s < JOB_NSTATES; s++)
			fprintf(f, "drilldyn_jobs{state=\"%s\"} %lld\n", store_state_name(s), n[s]);
		fprintf(f, "# HELP drilldyn_queue_depth Jobs waiting for a worker.\n"
			   "# TYPE drilldyn_queue_depth gauge\ndrilldyn_queue_depth %lld\n", n[JOB_QUEUED]);
	}
	fprintf(f, "# HELP drilldyn_workers_busy Worker processes running a job now.\n"
		   "# TYPE drilldyn_workers_busy gauge\ndrilldyn_workers_busy %d\n"
		   "# HELP drilldyn_workers Worker slots.\n# TYPE drilldyn_workers gauge\n"
		   "drilldyn_workers %d\n",
		srv_workers_running(h->ws), h->cfg->workers);
	fprintf(f, "# HELP drilldyn_cache_hits_total Submissions answered with an existing job "
		   "(single jobs and batch cases).\n# TYPE drilldyn_cache_hits_total counter\n"
		   "drilldyn_cache_hits_total %llu\n"
		   "# HELP drilldyn_jobs_submitted_total New jobs queued (single jobs and batch "
		   "cases).\n# TYPE drilldyn_jobs_submitted_total counter\n"
		   "drilldyn_jobs_submitted_total %llu\n"
		   "# HELP drilldyn_batches_total Batches accepted.\n"
		   "# TYPE drilldyn_batches_total counter\ndrilldyn_batches_total %llu\n"
		   "# HELP drilldyn_auth_failures_total Requests refused 401.\n"
		   "# TYPE drilldyn_auth_failures_total counter\ndrilldyn_auth_failures_total %llu\n"
		   "# HELP drilldyn_rate_limited_total Requests refused 429 for their key's rate.\n"
		   "# TYPE drilldyn_rate_limited_total counter\ndrilldyn_rate_limited_total %llu\n",
		atomic_load(&h->cache_hits), atomic_load(&h->jobs_new), atomic_load(&h->batches),
		atomic_load(&h->auth_failures), atomic_load(&h->rate_limited));
	if (fclose(f) != 0) {
		free(buf);
		return http_json(c, q, 500, NULL);
	}
	return http_send(c, q, 200, "text/plain; version=0.0.4; charset=utf-8", buf, len,
			 MHD_RESPMEM_MUST_FREE, NULL);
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
	if (q->key_id[0] && q->key_max_active > 0) {
		long long active = 0;
		if (store_count_active_by(h->st, q->key_id, &active) == STORE_OK &&
		    active >= q->key_max_active) {
			q->retry_after = HTTP_RETRY_AFTER_S;
			srv_error(&err, "quota_exceeded", NULL,
				  "the key %s has %lld jobs queued or running, its limit; retry when "
				  "one has ended (or submit a batch)", q->key_id, active);
			return http_error(c, q, &err, NULL);
		}
	}
	if (api_job_prepare(q->body ? q->body : "", q->len, &spec, &err) != 0)
		return http_error(c, q, &err, NULL);
	/* an upload the request names must exist, with the columns it maps, before queueing */
	if (api_job_check_uploads(&spec, h->uploads_dir, &err) != 0) {
		ret = http_error(c, q, &err, NULL);
		goto out;
	}
	if (spec.cost > h->cfg->job_cost_max) {
		srv_error(&err, "too_costly", "params",
			  "the %s job would take about %.3g s, above this server's limit of %.3g s; "
			  "ask for fewer modes, points or a shorter duration", spec.kind, spec.cost,
			  h->cfg->job_cost_max);
		ret = http_error(c, q, &err, NULL);
		goto out;
	}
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
		if (q->key_id[0])
			store_job_set_submitter(h->st, j.id, q->key_id);
		srv_log("job", "id=%s kind=%s status=queued cost=%.3g%s%s", j.id, j.kind, spec.cost,
			q->key_id[0] ? " key=" : "", q->key_id);
		atomic_fetch_add(&h->jobs_new, 1);
		srv_workers_wake(h->ws);
	} else {
		atomic_fetch_add(&h->cache_hits, 1);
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

static enum MHD_Result http_batch_submit(struct MHD_Connection *c, req *q)
{
	srv_http *h = q->h;
	api_error err;
	char id[40];
	int n = 0, n_new = 0, n_cached = 0;
	if (h->draining)
		return http_fail(c, q, "shutting_down", NULL,
				 "the server is shutting down and accepts no new batches");
	double t0 = srv_mono();
	if (srv_batch_submit(h->st, h->cfg, q->body ? q->body : "", q->len, id, &n, &n_new,
			     &n_cached, &err) != 0)
		return http_error(c, q, &err, NULL);
	srv_log("batch", "id=%s cases=%d new=%d cached=%d secs=%.3f", id, n, n_new, n_cached,
		srv_mono() - t0);
	if (n_new)
		srv_workers_wake(h->ws);
	atomic_fetch_add(&h->batches, 1);
	atomic_fetch_add(&h->jobs_new, (unsigned long long)n_new);
	atomic_fetch_add(&h->cache_hits, (unsigned long long)n_cached);
	char *out = NULL;
	if (srv_batch_render(h->st, id, 0, &out, &err) != 0)
		return http_error(c, q, &err, NULL);
	return http_json(c, q, 201, out);
}

static enum MHD_Result http_batch_get(struct MHD_Connection *c, req *q)
{
	api_error err;
	char *out = NULL;
	const char *format = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "format");
	if (format && strcmp(format, "json") != 0 && strcmp(format, "csv") != 0)
		return http_fail(c, q, "bad_request", "format", "format must be json or csv");
	int csv = format && strcmp(format, "csv") == 0;
	if (strcmp(q->method, "DELETE") == 0) {
		int cancelled = 0;
		int rc = store_batch_cancel(q->h->st, q->id, &cancelled);
		if (rc != STORE_OK) {
			srv_store_error(&err, rc, "batch");
			if (rc == STORE_ENOTFOUND)
				snprintf(err.message, sizeof err.message, "no batch %s", q->id);
			return http_error(c, q, &err, NULL);
		}
		srv_log("batch", "id=%s status=cancelled jobs=%d", q->id, cancelled);
		csv = 0;
	}
	if (srv_batch_render(q->h->st, q->id, csv, &out, &err) != 0)
		return http_error(c, q, &err, NULL);
	if (csv)
		return http_send(c, q, 200, "text/csv; charset=utf-8", out, strlen(out),
				 MHD_RESPMEM_MUST_FREE, NULL);
	return http_json(c, q, 200, out);
}

/* ---- Keys (admin): list, create (the key is in this answer only), revoke ------------------ */

static void http_key_json(void *ctx, const store_key *k, const char *label, long long created)
{
	json_t *arr = ctx;
	json_t *o = json_pack("{s:s, s:s, s:o, s:i, s:i, s:o}", "id", k->id, "role", k->role,
			      "created_at", http_time(created), "rate_per_min", k->rate_per_min,
			      "max_active", k->max_active, "revoked_at", http_time(k->revoked_ms));
	if (o && label)
		json_object_set_new(o, "label", json_string(label));
	if (o)
		json_array_append_new(arr, o);
}

static enum MHD_Result http_keys(struct MHD_Connection *c, req *q)
{
	api_error err;
	if (q->route == R_KEY) {
		int rc = store_key_revoke(q->h->st, q->id);
		if (rc != STORE_OK) {
			srv_store_error(&err, rc, "key");
			if (rc == STORE_ENOTFOUND)
				snprintf(err.message, sizeof err.message, "no active key %s", q->id);
			return http_error(c, q, &err, NULL);
		}
		srv_log("key", "id=%s status=revoked by=%s", q->id, q->key_id[0] ? q->key_id : "-");
		return http_jsonv(c, q, 200, json_pack("{s:s, s:b}", "id", q->id, "revoked", 1));
	}
	if (strcmp(q->method, "POST") == 0) {
		json_error_t je;
		const char *role = NULL, *label = NULL;
		int rate = 0, max_active = 0;
		json_t *b = json_loadb(q->body ? q->body : "", q->len, JSON_REJECT_DUPLICATES, &je);
		if (!b || json_unpack_ex(b, &je, JSON_STRICT, "{s:s, s?s, s?i, s?i}", "role", &role,
					 "label", &label, "rate_per_min", &rate, "max_active",
					 &max_active) != 0 ||
		    !srv_role_rank(role) || rate < 0 || max_active < 0 ||
		    (label && strlen(label) > SRV_MAX_LABEL_CHARS)) {
			json_decref(b);
			return http_fail(c, q, b ? "invalid_value" : "invalid_json", NULL,
					 "a key is {\"role\": \"read\"|\"submit\"|\"admin\", \"label\"?, "
					 "\"rate_per_min\"?, \"max_active\"?}");
		}
		char key[128], id[24];
		int rc = srv_key_new(q->h->st, role, label, rate, max_active, key, id);
		json_t *o = rc == 0 ? json_pack("{s:s, s:s, s:s}", "id", id, "role", role, "key", key)
				    : NULL;
		if (o)
			srv_log("key", "id=%s role=%s status=created by=%s", id, role,
				q->key_id[0] ? q->key_id : "-");
		json_decref(b); /* role and label were borrowed from it */
		if (!o)
			return http_fail(c, q, "internal", NULL, "cannot create the key");
		return http_jsonv(c, q, 201, o);
	}
	json_t *arr = json_array();
	if (!arr || store_key_list(q->h->st, http_key_json, arr) != STORE_OK) {
		json_decref(arr);
		return http_fail(c, q, "database_error", NULL, "cannot list keys");
	}
	return http_jsonv(c, q, 200, json_pack("{s:o}", "keys", arr));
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
	case R_BATCHES: return http_batch_submit(c, q);
	case R_BATCH: return http_batch_get(c, q);
	case R_KINDS: {
		const char *k = api_kinds_json();
		return http_send(c, q, 200, "application/json", (char *)k, strlen(k),
				 MHD_RESPMEM_PERSISTENT, NULL);
	}
	case R_HEALTH: return http_health(c, q);
	case R_METRICS: return http_metrics(c, q);
	case R_KEYS:
	case R_KEY: return http_keys(c, q);
	case R_STATIC: return http_static(c, q);
	default: return http_fail(c, q, "not_found", NULL, "no such resource");
	}
}

/* First call of a request: route, method, media type and declared size. */
static enum MHD_Result http_begin(struct MHD_Connection *c, req *q)
{
	api_error err;
	enum MHD_Result ret;
	if (q->http11 && !MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Host"))
		return http_fail(c, q, "bad_request", NULL, "an HTTP/1.1 request needs a Host header");
	if (q->route == R_NOTFOUND)
		return http_fail(c, q, "not_found", NULL, "no such resource");
	http_cors(c, q);
	const char *allow = http_allowed(q->route);
	if (strcmp(q->method, "OPTIONS") == 0)
		return http_preflight(c, q, allow);
	if (!http_method_ok(allow, q->method)) {
		srv_error(&err, "method_not_allowed", NULL, "%s is not allowed here; use %s",
			  q->method, allow);
		return http_error(c, q, &err, allow);
	}
	if (http_authorize(c, q, &ret) != 0)
		return ret;
	int post = strcmp(q->method, "POST") == 0;
	if (http_json_cap(q)) {
		if (!http_json_type(c))
			return http_fail(c, q, "unsupported_media_type", NULL,
					 q->route == R_JOBS	 ? "send the job request as application/json"
					 : q->route == R_BATCHES ? "send the batch as application/json"
								 : "send the request as application/json");
		if (http_declared_over(c, http_json_cap(q))) {
			q->too_large = 1;
			srv_error(&err, "too_large", NULL,
				  "the request body is larger than the limit of %zu bytes",
				  http_json_cap(q));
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
				q->up_error = errno ? errno : EIO;
				/* keep nothing of it: a full disk must not stay full of a part file */
				if (q->up_fd >= 0)
					close(q->up_fd);
				q->up_fd = -1;
				if (q->up_tmp[0])
					unlink(q->up_tmp);
				q->up_tmp[0] = '\0';
			} else {
				q->up_size += n;
				return MHD_YES;
			}
		}
	} else if (http_json_cap(q) && !q->too_large) {
		size_t jcap = http_json_cap(q);
		if (q->len + n > jcap) {
			q->too_large = 1;
			free(q->body);
			q->body = NULL;
			q->len = q->cap = 0;
		} else {
			if (q->len + n + 1 > q->cap) {
				size_t want = q->cap ? q->cap * 2 : 4096;
				while (want < q->len + n + 1)
					want *= 2;
				if (want > jcap + 1)
					want = jcap + 1;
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
		q->http11 = version && strcmp(version, "HTTP/1.1") == 0;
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
	if (q->too_large && http_json_cap(q)) {
		srv_error(&err, "too_large", NULL,
			  "the request body is larger than the limit of %zu bytes", http_json_cap(q));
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
	srv_log("request", "method=%s path=\"%s\" status=%d ms=%.1f%s%s%s", q->method, q->path,
		q->status, 1e3 * (srv_mono() - q->t0),
		toe == MHD_REQUEST_TERMINATED_COMPLETED_OK ? "" : " aborted=1",
		q->key_id[0] ? " key=" : "", q->key_id);
	double secs = srv_mono() - q->t0;
	if (q->status >= 100 && q->status < 600)
		atomic_fetch_add(&q->h->by_status[q->status], 1);
	int b = 0;
	while (b < HTTP_NLAT && secs > http_lat_bounds[b])
		b++;
	atomic_fetch_add(&q->h->lat_bucket[b], 1);
	atomic_fetch_add(&q->h->lat_sum_us, (unsigned long long)(secs * 1e6));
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

static int http_loopback(const char *host)
{
	return strcmp(host, "localhost") == 0 || strcmp(host, "::1") == 0 ||
	       strncmp(host, "127.", 4) == 0;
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
	pthread_mutex_init(&h->rl_lock, NULL);
	h->auth_on = cfg->auth == SRV_AUTH_ON ||
		     (cfg->auth == SRV_AUTH_AUTO && !http_loopback(cfg->listen_host));
	if (!h->auth_on)
		srv_log("server", "warning=\"API keys are off: anyone who can reach %s may submit "
			"jobs (set auth = on in the config to require keys)\"", cfg->listen_host);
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
	pthread_mutex_destroy(&h->rl_lock);
	free(h);
}
