/* server/http_int.h: what the files of the HTTP daemon share and nothing outside them sees:
 * the daemon's state, one request, the route table's row, response helpers (http.c), access
 * (access.c), connection hygiene (guard.c), metrics (metrics.c), uploads (uploads.c) and
 * the handlers of routes.c. */
#ifndef HTTP_INT_H
#define HTTP_INT_H

#include <jansson.h>
#include <microhttpd.h>
#include <nettle/sha2.h>
#include <pthread.h>
#include <stdatomic.h>

#include "srv.h"

/* Seconds a client is told to wait (Retry-After) after 503 and a quota 429. */
#define HTTP_RETRY_AFTER_S 5
/* Buckets of the request latency histogram of /metrics (metrics.c holds the bounds). */
#define HTTP_NLAT 11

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
	/* per-key token buckets (capacity: a minute's worth), access.c */
	pthread_mutex_t rl_lock;
	struct {
		char id[24];
		double tokens, t;
	} buckets[SRV_MAX_RATE_BUCKETS];
	int nbuckets, next_bucket;
	/* metrics (metrics.c renders them; any file counts) */
	atomic_ullong by_status[600];
	atomic_ullong lat_bucket[HTTP_NLAT + 1];
	atomic_ullong lat_sum_us;
	atomic_ullong cache_hits, jobs_new, batches, batch_cases, auth_failures, rate_limited;
	struct http_guard *guard; /* connection hygiene (guard.c) */
	struct http_rcache *rcache; /* hot results (result_cache.c); NULL: none */
};

typedef struct http_guard http_guard;
typedef struct http_conn http_conn;

/* The role a route needs: the ranks of srv_role_rank (admin.c), 0 for none. */
enum { HTTP_ROLE_NONE = 0, HTTP_ROLE_READ = 1, HTTP_ROLE_SUBMIT = 2, HTTP_ROLE_ADMIN = 3 };
/* What a route does with a request body. */
enum {
	HTTP_BODY_NONE,   /* drained (up to SRV_MAX_DRAIN) and ignored */
	HTTP_BODY_JSON,   /* application/json into memory, up to the row's cap */
	HTTP_BODY_UPLOAD, /* raw bytes streamed to a file, up to the configured upload_max */
};

enum { P_BODY, P_DONE, P_WAITING };

typedef struct http_route http_route;

/* One request (MHD's con_cls). */
typedef struct {
	srv_http *h;
	double t0;
	char method[16];
	char path[SRV_MAX_PATH + 1];
	char id[40];              /* the {id} of the path */
	const http_route *route;  /* the row that answers; NULL: 404 or 405 */
	char allow[40];           /* the methods the path answers ("GET, HEAD"); "" none: 404 */
	int api;                  /* 0 for the dashboard's files (Cache-Control: no-cache) */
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
	struct http_upload_pipe *up_pipe; /* hash and check beside the upload (uploads.c) */
	unsigned long long up_size;
	int up_error;
	/* ?wait */
	srv_waiter waiter;
	int wait_status;
	int wait_cached;
	/* access */
	char key_id[24]; /* "" when no key (auth off) */
	int key_rate, key_max_active;
	int key_admin;   /* the key's role is admin: it sees every key's jobs (tenancy) */
	long long key_cost_budget, key_batch_cases_max; /* the key's budgets, 0: none */
	int retry_after;  /* Retry-After seconds on the answer, 0: none */
	char origin[SRV_MAX_ORIGIN]; /* an allowed CORS origin to echo, "" */
	int http11;
	/* connection hygiene (guard.c) */
	http_conn *conn;        /* the socket's guard state (NULL: not guarded) */
	char client[46];        /* the client's address (X-Forwarded-For behind a trusted proxy) */
	int started;            /* the first access call has been made */
	int bad_path;           /* the raw path holds a NUL or control character (%00...) */
	int wait_slot;          /* holds one of the wait cap's slots */
	int close;              /* the answer ends the connection (Connection: close) */
} req;

/* A handler answers a routed request (its body, if any, is complete in q). */
typedef enum MHD_Result (*http_handler)(struct MHD_Connection *c, req *q);

/* One row of the route table (routes.c). */
struct http_route {
	const char *methods;   /* "GET, HEAD", "POST", "DELETE": the row's part of Allow */
	const char *pattern;   /* "/api/v1/jobs/{id}/result"; "{static}": the dashboard's files */
	int role;              /* HTTP_ROLE_*: the least role of the key (when auth is on) */
	int body;              /* HTTP_BODY_* */
	size_t body_cap;       /* HTTP_BODY_JSON: bytes; HTTP_BODY_UPLOAD takes cfg->upload_max */
	const char *body_what; /* HTTP_BODY_JSON: what the 415 asks for ("the job request") */
	http_handler handler;
};

/* ---- The route table (routes.c) --------------------------------------------------------- */
/* The rows, in matching order, and their count (the test of the table reads them too). */
extern const http_route http_routes[];
extern const int http_nroutes;
/* Routes q (method and path set): q->route is the row for the path and method or NULL;
 * q->allow lists the path's methods ("" when no row has the path); q->id its {id};
 * q->api is 0 for dashboard files. */
void http_route_find(req *q);
/* 1 when method is one of the comma-separated methods. */
int http_method_ok(const char *methods, const char *method);
/* The JSON body cap of q's route (0: the route takes no JSON body). */
size_t http_json_cap(const req *q);

/* ---- Responses (http.c) ----------------------------------------------------------------- */
/* The security and caching headers of every answer; api: no-store, else no-cache. */
void http_headers(struct MHD_Response *r, const char *content_type, int api);
/* Queues status with body (taking ownership when mode is MHD_RESPMEM_MUST_FREE) and the
 * headers q calls for (Allow when allow is not NULL, Retry-After, CORS); q->phase P_DONE. */
enum MHD_Result http_send(struct MHD_Connection *c, req *q, int status, const char *content_type,
			  char *body, size_t len, enum MHD_ResponseMemoryMode mode, const char *allow);
/* JSON text (steals json; NULL: a 500 out_of_memory) or a JSON value (steals v). */
enum MHD_Result http_json(struct MHD_Connection *c, req *q, int status, char *json);
enum MHD_Result http_jsonv(struct MHD_Connection *c, req *q, int status, json_t *v);
/* Every 4xx/5xx: {"error":{"code","message","path"?}}, the status from status.c's table. */
enum MHD_Result http_error(struct MHD_Connection *c, req *q, const api_error *err, const char *allow);
/* http_error for a server-side code and a fixed message. */
enum MHD_Result http_fail(struct MHD_Connection *c, req *q, const char *code, const char *path,
			  const char *msg);
/* ISO-8601 time of ms since the epoch; null for 0 (new reference). */
json_t *http_time(long long ms);
/* 1 when s[0..n) is a job, batch or key id: 1 to 39 lowercase letters and digits. */
int http_valid_id(const char *s, size_t n);
/* A query number in [lo, hi]; 0 when absent, 1 when set, -1 when malformed. */
int http_query_num(struct MHD_Connection *c, const char *name, double lo, double hi, double *out);
/* The request's media type: Content-Type without its parameters (not NUL-terminated, its
 * length in *n), borrowed from MHD; NULL when the request has none. */
const char *http_media_type(struct MHD_Connection *c, size_t *n);
/* Content-Length over cap (a missing or chunked one is checked while reading). */
int http_declared_over(struct MHD_Connection *c, unsigned long long cap);

/* ---- Job and batch handlers (jobs.c) ---------------------------------------------------- */
/* Answers with the job id (status, cached as given), or suspends the connection until the
 * job ends when wait_s > 0 (the daemon calls this again, with wait_s 0, on resuming). */
enum MHD_Result http_answer_job(struct MHD_Connection *c, req *q, const char *id, int status,
				int cached, double wait_s);
enum MHD_Result http_submit(struct MHD_Connection *c, req *q);       /* POST jobs */
enum MHD_Result http_list(struct MHD_Connection *c, req *q);         /* GET jobs */
enum MHD_Result http_job_get(struct MHD_Connection *c, req *q);      /* GET jobs/{id} */
enum MHD_Result http_cancel(struct MHD_Connection *c, req *q);       /* DELETE jobs/{id} */
enum MHD_Result http_result(struct MHD_Connection *c, req *q);       /* GET jobs/{id}/result */
enum MHD_Result http_batch_submit(struct MHD_Connection *c, req *q); /* POST batches */
enum MHD_Result http_batch_list(struct MHD_Connection *c, req *q);   /* GET batches */
enum MHD_Result http_batch_get(struct MHD_Connection *c, req *q);    /* GET batches/{id} */
enum MHD_Result http_batch_cancel(struct MHD_Connection *c, req *q); /* DELETE batches/{id} */

/* ---- Hot results (result_cache.c) --------------------------------------------------------- */
typedef struct http_rcache http_rcache;
/* A cache of at most cap bytes of answers (NULL when out of memory); _free drops it all
 * (after the daemon has stopped). */
http_rcache *http_rcache_alloc(size_t cap);
void http_rcache_free(http_rcache *rc);
/* The ETag of the result of job_id in variant ("json", "full"...) into out[cap]. */
void http_result_etag(const char *job_id, const char *variant, char *out, size_t cap);
/* 1 when the request's If-None-Match names etag (or is "*"). */
int http_etag_matches(struct MHD_Connection *c, const char *etag);
/* Answers q (job q->id, variant) from the cache: 1 and *ret set (200, or 304 for a matching
 * If-None-Match), 0 when not cached or q needs headers of its own. Thread-safe. */
int http_rcache_answer(struct MHD_Connection *c, req *q, const char *variant, enum MHD_Result *ret);
/* Answers 200 with body (taken: freed by MHD) and its ETag, and keeps the answer in the
 * cache when it fits. Thread-safe. */
enum MHD_Result http_rcache_send(struct MHD_Connection *c, req *q, const char *variant,
				 const char *content_type, char *body, size_t len);
/* The JSON answer of a large result (decimate.c): when json (len bytes) is over
 * SRV_RESULT_JSON_FULL_MAX, its series longer than SRV_RESULT_SERIES_POINTS thinned into *out
 * (new, caller frees; NULL when nothing was thinned). 0, or -1 when json cannot be read or
 * memory ran out (*out NULL: answer the full result). */
int http_result_decimate(const char *job_id, const char *json, size_t len, char **out);

/* ---- Access: API keys, roles, rates, CORS (access.c) ------------------------------------- */
/* q's tenancy (srv_tenant): its key, its owner filter (NULL for admin and auth off) and
 * budgets. */
void http_tenant(const req *q, srv_tenant *t);
/* 0 when q may see obj_id (a job or a batch: auth off, admin, or a key that owns it); else
 * -1 with *ret the 404 of a missing `what` ("job", "batch"): no existence leak. */
int http_tenant_check(struct MHD_Connection *c, req *q, const char *obj_id, const char *what,
		      enum MHD_Result *ret);
/* The answer to err: a 429 naming t's budget (error.budget, .limit, .used, .asked) when a
 * budget refused, else err as it is. */
enum MHD_Result http_tenant_error(struct MHD_Connection *c, req *q, const srv_tenant *t,
				  const api_error *err);
/* 0 when the request may go on; otherwise an answer was queued in *ret (401, 403, 429). */
int http_authorize(struct MHD_Connection *c, req *q, enum MHD_Result *ret);
/* Sets q->origin to the request's Origin when cors_origins allows it. */
void http_cors(struct MHD_Connection *c, req *q);
/* The answer to OPTIONS: 204 with Allow, and the CORS preflight headers for an allowed origin. */
enum MHD_Result http_preflight(struct MHD_Connection *c, req *q, const char *allow);
/* /api/v1/keys (admin): list, create (the key is in this answer only), revoke. */
enum MHD_Result http_keys_list(struct MHD_Connection *c, req *q);
enum MHD_Result http_key_create(struct MHD_Connection *c, req *q);
enum MHD_Result http_key_revoke(struct MHD_Connection *c, req *q);

/* ---- Connection hygiene (guard.c) ---------------------------------------------------------- */
/* Starts the guard's state and sweep thread into h->guard (before the daemon); 0 or -1. */
int http_guard_start(srv_http *h);
/* Stops the sweep and frees h->guard (after the daemon has stopped). Idempotent. */
void http_guard_stop(srv_http *h);
/* MHD_OPTION_NOTIFY_CONNECTION (cls: h): a new socket gets its http_conn, counted against
 * its address; one over connection_limit or per_ip_limit is answered 503 and closed. */
void http_guard_notify(void *cls, struct MHD_Connection *c, void **socket_context,
		       enum MHD_ConnectionNotificationCode code);
/* The socket's http_conn (borrowed; NULL when not guarded). */
http_conn *http_guard_conn(struct MHD_Connection *c);
/* 1 when k was refused at accept (a 503 is already written: answer nothing more). */
int http_guard_refused(const http_conn *k);
/* The client's address into out: the peer, or behind a trusted proxy the rightmost
 * X-Forwarded-For address that is not itself a trusted proxy. */
void http_guard_client(srv_http *h, struct MHD_Connection *c, const http_conn *k, char *out,
		       size_t cap);
/* The head is complete: k's body phase begins, counted against client. 0, or -1 when
 * client is over per_ip_limit (answer 503 too_many_connections and close). */
int http_guard_request(srv_http *h, http_conn *k, const char *client);
/* n body bytes arrived (for the minimum rate). Any thread. */
void http_guard_body(http_conn *k, size_t n);
/* The request is received (or answered early): k stops counting and has no deadline. */
void http_guard_received(srv_http *h, http_conn *k);
/* The answer is done: k waits for its next head (header_timeout, counted again). */
void http_guard_idle(srv_http *h, http_conn *k);
/* Takes a slot of the wait cap for client: 0, 1 over wait_per_ip_limit, 2 over wait_limit.
 * http_guard_wait_put gives it back. Thread-safe. */
int http_guard_wait_take(srv_http *h, const char *client);
void http_guard_wait_put(srv_http *h, const char *client);
/* Seconds client must wait before its next try of a key (0: it may try now); and the
 * count of one failed key. Thread-safe. */
int http_guard_auth_blocked(srv_http *h, const char *client);
void http_guard_auth_failed(srv_http *h, const char *client);

/* ---- Metrics (metrics.c) ------------------------------------------------------------------ */
/* Counts a finished request: its status and its time from the first byte (s). Thread-safe. */
void http_metrics_observe(srv_http *h, int status, double secs);
/* GET /metrics: Prometheus text format 0.0.4. */
enum MHD_Result http_metrics(struct MHD_Connection *c, req *q);

/* ---- Uploads (uploads.c): streamed to DATA/uploads/tmp-*, hashed, renamed to the hash ---- */
/* First call of POST /api/v1/uploads: media type, declared size, the temporary file. MHD_YES
 * to read the body, or an error answer was queued. */
enum MHD_Result http_upload_begin(struct MHD_Connection *c, req *q);
/* Body bytes: to the temporary file while under the cap; 0, or -1 when nothing is kept
 * (over the cap or a write error: the caller drains the rest). */
int http_upload_body(req *q, const char *data, size_t n);
/* Discards a partial or rejected upload (any time; idempotent). */
void http_upload_discard(req *q);
/* The handler: checks, inspects and stores the upload; 201 new, 200 already stored. */
enum MHD_Result http_upload_finish(struct MHD_Connection *c, req *q);

#endif
