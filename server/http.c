/* server/http.c: the libmicrohttpd daemon and the life of a request: route (routes.c),
 * method, access (access.c), media type and declared size, the body (JSON into a capped
 * buffer, uploads streamed by uploads.c), dispatch to the route's handler, ?wait resumption,
 * the request log line; and the response helpers every handler answers with (security
 * headers, JSON, errors with their status from status.c's table).
 * No solving here: a request is validated by api/, committed by the store and answered.
 *
 * Decision where DESIGN is silent: query parameters that make no sense are 400 bad_request
 * with error.path naming them; 422 stays for invalid values inside the request body (api/). */
#include "http_int.h"

#include <errno.h>
#include <math.h>
#include <netdb.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

/* Seconds a stopping server gives requests in flight to finish their answers. */
#define HTTP_STOP_GRACE_S 3.0

/* ---- Responses ------------------------------------------------------------------------ */

void http_headers(struct MHD_Response *r, const char *content_type, int api)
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

enum MHD_Result http_send(struct MHD_Connection *c, req *q, int status,
				 const char *content_type, char *body, size_t len,
				 enum MHD_ResponseMemoryMode mode, const char *allow)
{
	struct MHD_Response *r = MHD_create_response_from_buffer(len, body, mode);
	if (!r) {
		if (mode == MHD_RESPMEM_MUST_FREE)
			free(body);
		return MHD_NO;
	}
	http_headers(r, content_type, q->api);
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
	if (q->close)
		MHD_add_response_header(r, "Connection", "close");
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

enum MHD_Result http_json(struct MHD_Connection *c, req *q, int status, char *json)
{
	static const char oom[] = "{\"error\":{\"code\":\"out_of_memory\",\"message\":"
				  "\"out of memory\"}}";
	if (!json)
		return http_send(c, q, 500, "application/json", (char *)oom, sizeof oom - 1,
				 MHD_RESPMEM_PERSISTENT, NULL);
	return http_send(c, q, status, "application/json", json, strlen(json),
			 MHD_RESPMEM_MUST_FREE, NULL);
}

enum MHD_Result http_jsonv(struct MHD_Connection *c, req *q, int status, json_t *v)
{
	char *s = v ? json_dumps(v, JSON_COMPACT) : NULL;
	json_decref(v);
	return http_json(c, q, status, s);
}

/* Replaces every byte of s that is not part of well-formed UTF-8 (RFC 3629: no overlong
 * forms, surrogates or code points past U+10FFFF) with '?', in place: a message that
 * quotes a client's bytes, or was cut by a length limit, stays valid JSON text. */
static void http_utf8_clean(char *s)
{
	unsigned char *p = (unsigned char *)s;
	while (*p) {
		unsigned c = p[0];
		int n = c < 0x80 ? 1 : (c & 0xE0) == 0xC0 ? 2 : (c & 0xF0) == 0xE0 ? 3 : (c & 0xF8) == 0xF0 ? 4 : 0;
		int ok = n > 0;
		unsigned cp = n == 1 ? c : n == 2 ? c & 0x1F : n == 3 ? c & 0x0F : c & 0x07;
		for (int i = 1; ok && i < n; i++) {
			ok = (p[i] & 0xC0) == 0x80;
			cp = (cp << 6) | (p[i] & 0x3Fu);
		}
		if (ok && n > 1)
			ok = !(n == 2 && cp < 0x80) && !(n == 3 && cp < 0x800) && !(n == 4 && cp < 0x10000) &&
			     !(cp >= 0xD800 && cp <= 0xDFFF) && cp <= 0x10FFFF;
		if (!ok) {
			*p++ = '?';
			continue;
		}
		p += n;
	}
}

/* Every 4xx/5xx: {"error":{"code","message","path"?}}, the status from the one table;
 * the message and path cleaned to UTF-8 (api_error_json escapes quotes and controls). */
enum MHD_Result http_error(struct MHD_Connection *c, req *q, const api_error *err_in,
				  const char *allow)
{
	api_error e = *err_in, *err = &e;
	http_utf8_clean(e.message);
	http_utf8_clean(e.path);
	int status = srv_http_status(err->code);
	char *s = api_error_json(err);
	if (!s)
		return http_json(c, q, 500, NULL);
	return http_send(c, q, status, "application/json", s, strlen(s), MHD_RESPMEM_MUST_FREE,
			 allow);
}

enum MHD_Result http_fail(struct MHD_Connection *c, req *q, const char *code,
				 const char *path, const char *msg)
{
	api_error err;
	srv_error(&err, code, path, "%s", msg);
	return http_error(c, q, &err, NULL);
}

json_t *http_time(long long ms)
{
	char buf[40];
	if (ms <= 0)
		return json_null();
	srv_iso8601(ms, buf, sizeof buf);
	return json_string(buf);
}

int http_valid_id(const char *s, size_t n)
{
	if (n == 0 || n >= 40)
		return 0;
	for (size_t i = 0; i < n; i++)
		if (!((s[i] >= 'a' && s[i] <= 'z') || (s[i] >= '0' && s[i] <= '9')))
			return 0;
	return 1;
}

const char *http_media_type(struct MHD_Connection *c, size_t *n)
{
	const char *ct = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Content-Type");
	if (!ct)
		return NULL;
	while (*ct == ' ')
		ct++;
	*n = strcspn(ct, "; ");
	return ct;
}

/* application/json (any parameters) or no Content-Type at all. */
static int http_json_type(struct MHD_Connection *c)
{
	size_t n = 0;
	const char *ct = http_media_type(c, &n);
	return !ct || (n == 16 && strncasecmp(ct, "application/json", 16) == 0);
}

int http_declared_over(struct MHD_Connection *c, unsigned long long cap)
{
	const char *cl = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Content-Length");
	if (!cl)
		return 0;
	char *end = NULL;
	errno = 0;
	unsigned long long v = strtoull(cl, &end, 10);
	return errno == ERANGE || (end != cl && v > cap);
}

int http_query_num(struct MHD_Connection *c, const char *name, double lo, double hi,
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

/* A POST that carries no bytes (or only white space, for JSON): most often curl -d @FILE or
 * --data-binary @FILE with a FILE curl cannot read, which curl only warns about before it
 * sends an empty body. */
static int http_body_empty(const req *q)
{
	if (q->route->body == HTTP_BODY_UPLOAD)
		return !q->too_large && !q->up_error && q->up_size == 0;
	if (!http_json_cap(q) || q->too_large)
		return 0;
	for (size_t i = 0; i < q->len; i++)
		if (q->body[i] != ' ' && q->body[i] != '\t' && q->body[i] != '\r' && q->body[i] != '\n')
			return 0;
	return 1;
}

/* 400 empty_body, naming the curl mistake that usually causes it. */
static enum MHD_Result http_empty_body(struct MHD_Connection *c, req *q)
{
	int upload = q->route->body == HTTP_BODY_UPLOAD;
	if (upload)
		http_upload_discard(q);
	return http_fail(c, q, "empty_body", NULL,
			 upload ? "the upload has no body: send the log file's bytes. curl -d @FILE "
				  "or --data-binary @FILE sends an empty body when FILE cannot be "
				  "read: check the file name and the folder curl runs in"
				: "the request has no body: send the JSON request. curl -d @FILE "
				  "sends an empty body when FILE cannot be read, and -d @- when "
				  "nothing comes through the pipe: check the file name, the folder "
				  "curl runs in and the command before the pipe");
}

/* ---- Framing -------------------------------------------------------------------------- */
/* libmicrohttpd 0.9.75 itself answers a Content-Length that is not a number (-5, 12abc)
 * with 400 and closes, before the access handler is called (it writes its status line and
 * headers twice: its bug, out of drilldyn's reach; nothing after it is read as a request).
 * It does NOT refuse a second Content-Length (it uses the first and parses the
 * body's rest as the next request: request smuggling), Content-Length together with
 * Transfer-Encoding (it uses chunked), nor a Transfer-Encoding other than chunked (it
 * waits for a body it cannot delimit until the timeout). drilldyn refuses all of those
 * with 400 and closes the connection, before any body is read (RFC 9112 6.1, 6.3). */
typedef struct {
	int ncl, nte, bad_cl, bad_te;
} http_framing;

static enum MHD_Result http_framing_header(void *cls, enum MHD_ValueKind kind, const char *key,
					   const char *value)
{
	http_framing *f = cls;
	(void)kind;
	if (!key)
		return MHD_YES;
	if (strcasecmp(key, "Content-Length") == 0) {
		size_t n = value ? strspn(value, "0123456789") : 0;
		f->ncl++;
		f->bad_cl |= n == 0 || n > 18 || value[n] != '\0';
	} else if (strcasecmp(key, "Transfer-Encoding") == 0) {
		f->nte++;
		f->bad_te |= !value || strcasecmp(value, "chunked") != 0;
	}
	return MHD_YES;
}

/* NULL when the request's framing is sound, else why not. */
static const char *http_framing_error(struct MHD_Connection *c)
{
	http_framing f = {0, 0, 0, 0};
	MHD_get_connection_values(c, MHD_HEADER_KIND, http_framing_header, &f);
	if (f.ncl > 1)
		return "the request has more than one Content-Length header";
	if (f.bad_cl)
		return "Content-Length must be a non-negative whole number of bytes";
	if (f.nte && f.ncl)
		return "a request may have Content-Length or Transfer-Encoding, not both";
	if (f.nte > 1 || f.bad_te)
		return "the only Transfer-Encoding accepted is chunked";
	return NULL;
}

/* 1 when the raw (still percent-encoded) URI has a control byte, %00 anywhere, or a
 * percent-encoded control character in its path: MHD decodes the path before the handler
 * sees it, and a %00 would cut it short ("/index.html%00.js" would serve index.html). */
static int http_raw_uri_bad(const char *uri)
{
	int in_path = 1;
	for (const unsigned char *p = (const unsigned char *)uri; *p; p++) {
		if (*p < 0x20 || *p == 0x7f)
			return 1;
		if (*p == '?')
			in_path = 0;
		if (*p == '%' && p[1] && p[2]) {
			int hi = p[1] >= '0' && p[1] <= '9' ? p[1] - '0' : (p[1] | 0x20) - 'a' + 10;
			int lo = p[2] >= '0' && p[2] <= '9' ? p[2] - '0' : (p[2] | 0x20) - 'a' + 10;
			if (hi >= 0 && hi < 16 && lo >= 0 && lo < 16) {
				int v = hi * 16 + lo;
				if (v == 0 || (in_path && (v < 0x20 || v == 0x7f)))
					return 1;
			}
		}
	}
	return 0;
}

/* A new request (MHD_OPTION_URI_LOG_CALLBACK: the raw URI, before MHD decodes it): its
 * req, which becomes *con_cls. NULL when out of memory (the access handler tries again). */
static void *http_uri_log(void *cls, const char *uri, struct MHD_Connection *c)
{
	req *q = calloc(1, sizeof *q);
	if (!q)
		return NULL;
	q->h = cls;
	q->t0 = srv_mono();
	q->up_fd = -1;
	q->api = 1;
	q->conn = http_guard_conn(c);
	q->bad_path = uri && http_raw_uri_bad(uri);
	return q;
}

/* ---- MHD callbacks -------------------------------------------------------------------- */

/* First call of a request: connection limits, framing, route, method, access, media type
 * and declared size. */
static enum MHD_Result http_begin(struct MHD_Connection *c, req *q)
{
	api_error err;
	enum MHD_Result ret;
	const char *bad;
	http_guard_client(q->h, c, q->conn, q->client, sizeof q->client);
	if (http_guard_request(q->h, q->conn, q->client) != 0) {
		q->close = 1;
		q->retry_after = HTTP_RETRY_AFTER_S;
		return http_fail(c, q, "too_many_connections", NULL,
				 "too many connections from this address are sending requests "
				 "(per_ip_limit); retry in a few seconds");
	}
	if ((bad = http_framing_error(c)) != NULL) {
		q->close = 1;
		return http_fail(c, q, "bad_request", NULL, bad);
	}
	if (q->bad_path)
		return http_fail(c, q, "bad_request", NULL,
				 "the request path contains a NUL or control character");
	if (q->http11 && !MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Host"))
		return http_fail(c, q, "bad_request", NULL, "an HTTP/1.1 request needs a Host header");
	if (!q->allow[0])
		return http_fail(c, q, "not_found", NULL, "no such resource");
	http_cors(c, q);
	if (strcmp(q->method, "OPTIONS") == 0)
		return http_preflight(c, q, q->allow);
	if (!q->route) {
		srv_error(&err, "method_not_allowed", NULL, "%s is not allowed here; use %s",
			  q->method, q->allow);
		return http_error(c, q, &err, q->allow);
	}
	if (http_authorize(c, q, &ret) != 0)
		return ret;
	if (q->route->body == HTTP_BODY_JSON) {
		if (!http_json_type(c)) {
			char msg[96];
			snprintf(msg, sizeof msg, "send %s as application/json", q->route->body_what);
			return http_fail(c, q, "unsupported_media_type", NULL, msg);
		}
		if (http_declared_over(c, q->route->body_cap)) {
			q->too_large = 1;
			srv_error(&err, "too_large", NULL,
				  "the request body is larger than the limit of %zu bytes",
				  q->route->body_cap);
			return http_error(c, q, &err, NULL);
		}
	}
	if (q->route->body == HTTP_BODY_UPLOAD)
		return http_upload_begin(c, q);
	return MHD_YES;
}

/* Body bytes: JSON into a capped buffer, uploads to the temp file, others drained. */
static enum MHD_Result http_body(req *q, const char *data, size_t n)
{
	size_t jcap = http_json_cap(q);
	if (q->route->body == HTTP_BODY_UPLOAD) {
		if (http_upload_body(q, data, n) == 0)
			return MHD_YES;
	} else if (jcap && !q->too_large) {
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
	enum MHD_Result r;

	if (!q) {
		q = http_uri_log(h, NULL, c);
		if (!q)
			return MHD_NO;
		*con_cls = q;
	}
	if (!q->started) {
		q->started = 1;
		snprintf(q->method, sizeof q->method, "%s", method);
		snprintf(q->path, sizeof q->path, "%s", url);
		q->http11 = version && strcmp(version, "HTTP/1.1") == 0;
		atomic_fetch_add(&h->active, 1);
		if (http_guard_refused(q->conn))
			return MHD_NO; /* answered 503 at accept */
		if (strlen(url) <= SRV_MAX_PATH)
			http_route_find(q);
		r = http_begin(c, q);
		if (q->phase != P_BODY)
			http_guard_received(h, q->conn); /* answered early: no body is read */
		return r;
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
		http_guard_body(q->conn, *upload_data_size);
		r = http_body(q, upload_data, *upload_data_size);
		*upload_data_size = 0;
		return r;
	}
	http_guard_received(h, q->conn); /* the whole request is in */
	if (q->too_large && http_json_cap(q)) {
		srv_error(&err, "too_large", NULL,
			  "the request body is larger than the limit of %zu bytes", http_json_cap(q));
		return http_error(c, q, &err, NULL);
	}
	if (strcmp(q->method, "POST") == 0 && http_body_empty(q))
		return http_empty_body(c, q);
	return q->route->handler(c, q);
}

static void http_completed(void *cls, struct MHD_Connection *c, void **con_cls,
			   enum MHD_RequestTerminationCode toe)
{
	req *q = *con_cls;
	if (!q)
		return;
	http_upload_discard(q); /* a partial upload never survives its request */
	if (q->wait_slot)
		http_guard_wait_put(q->h, q->client);
	if (toe == MHD_REQUEST_TERMINATED_COMPLETED_OK && !q->close)
		http_guard_idle(q->h, q->conn);
	if (!q->started) {
		/* MHD refused the head itself (and logged why): not a request of ours */
		free(q);
		*con_cls = NULL;
		return;
	}
	/* MHD has percent-decoded the path: no control bytes or quotes into the log */
	for (unsigned char *p = (unsigned char *)q->path; *p; p++)
		if (*p < 0x20 || *p == 0x7f || *p == '"' || *p == '\\')
			*p = '?';
	for (unsigned char *p = (unsigned char *)q->method; *p; p++)
		if (*p <= 0x20 || *p >= 0x7f || *p == '"')
			*p = '?';
	srv_log("request", "method=%s path=\"%s\" status=%d ms=%.1f%s%s%s addr=%s", q->method,
		q->path, q->status, 1e3 * (srv_mono() - q->t0),
		toe == MHD_REQUEST_TERMINATED_COMPLETED_OK ? "" : " aborted=1",
		q->key_id[0] ? " key=" : "", q->key_id, q->client[0] ? q->client : "-");
	http_metrics_observe(q->h, q->status, srv_mono() - q->t0);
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
	if (http_guard_start(h) != 0) {
		snprintf(err, errlen, "cannot start the connection guard");
		goto out;
	}
	h->rcache = http_rcache_alloc(SRV_RESULT_CACHE_BYTES); /* NULL: results from the store */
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
		/* per_ip_limit and the spare are guard.c's: MHD's own per-IP limit resets the
		 * connection and counts suspended waits */
		MHD_OPTION_CONNECTION_LIMIT, (unsigned)(cfg->connection_limit + SRV_CONN_SPARE),
		MHD_OPTION_CONNECTION_TIMEOUT, (unsigned)cfg->connection_timeout_s,
		MHD_OPTION_NOTIFY_CONNECTION, http_guard_notify, h,
		MHD_OPTION_URI_LOG_CALLBACK, http_uri_log, h,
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
		http_guard_stop(h);
		http_rcache_free(h->rcache);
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
	http_guard_stop(h);
	http_rcache_free(h->rcache);
	if (listen_fd != MHD_INVALID_SOCKET)
		close(listen_fd);
	pthread_mutex_destroy(&h->rl_lock);
	free(h);
}
