/* client/submit.c: build/drilldyn-submit, the field engineer's command-line client: submits a
 * job or a batch file to a drilldyn server, shows progress, and writes the results (JSON and
 * CSV) to a folder. Plain POSIX sockets and HTTP/1.1 (no TLS: reach a remote server through
 * its reverse proxy on a trusted network or an SSH tunnel), jansson for JSON.
 *
 * Resilience: a submission answered 503 or 429 is retried after Retry-After (or a growing
 * back-off); a network cut while watching is retried until --timeout; the id of what was
 * submitted is written to OUT/submission.json first, so `--resume OUT` continues watching
 * after the client itself was stopped. Submitting again is safe too: the server's cache
 * answers an identical request with the existing job. */
#include <errno.h>
#include <fcntl.h>
#include <jansson.h>
#include <netdb.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

/* ---- Limits (one line each on why) ----------------------------------------------------- */
/* An answer we keep in memory: a 10 000-case batch summary is a few MB; results can be
 * large (shapes), the server caps them at 64 MiB. */
#define SUB_MAX_RESPONSE (80u << 20)
/* A file to submit: the server's batch limit is 32 MiB. */
#define SUB_MAX_FILE (32u << 20)
/* Seconds a connection may stay silent before we count it as cut. */
#define SUB_IO_TIMEOUT_S 75
/* Back-off between retries grows to this many seconds. */
#define SUB_MAX_BACKOFF_S 30
/* Header lines of an answer we read. */
#define SUB_MAX_HEADER 16384

typedef struct {
	char host[256];
	char port[16];
	char prefix[256];
	char key[256];
	int verbose;
} sub_server;

typedef struct {
	int status; /* HTTP status; 0 when the connection failed */
	double retry_after;
	char *body; /* NUL-terminated; caller frees */
	size_t len;
} sub_response;

static void sub_msg(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static void sub_msg(const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	fputs("drilldyn-submit: ", stderr);
	vfprintf(stderr, fmt, ap);
	fputc('\n', stderr);
	va_end(ap);
}

static double sub_now(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void sub_sleep(double s)
{
	if (s <= 0)
		return;
	struct timespec ts = {(time_t)s, (long)((s - (double)(time_t)s) * 1e9)};
	while (nanosleep(&ts, &ts) != 0 && errno == EINTR)
		;
}

/* http://HOST[:PORT][/PREFIX] */
static int sub_parse_url(sub_server *sv, const char *url)
{
	const char *p = url;
	if (strncmp(p, "http://", 7) != 0)
		return -1;
	p += 7;
	const char *slash = strchr(p, '/');
	size_t hl = slash ? (size_t)(slash - p) : strlen(p);
	char hp[250];
	if (hl == 0 || hl >= sizeof hp)
		return -1;
	memcpy(hp, p, hl);
	hp[hl] = '\0';
	char *colon = strrchr(hp, ':');
	if (hp[0] == '[') { /* [v6]:port */
		char *rb = strchr(hp, ']');
		if (!rb)
			return -1;
		*rb = '\0';
		snprintf(sv->host, sizeof sv->host, "%s", hp + 1);
		colon = rb[1] == ':' ? rb + 1 : NULL;
	} else {
		if (colon)
			*colon = '\0';
		snprintf(sv->host, sizeof sv->host, "%s", hp);
	}
	snprintf(sv->port, sizeof sv->port, "%s", colon ? colon + 1 : "80");
	snprintf(sv->prefix, sizeof sv->prefix, "%s", slash ? slash : "");
	size_t n = strlen(sv->prefix);
	while (n > 0 && sv->prefix[n - 1] == '/')
		sv->prefix[--n] = '\0';
	return sv->host[0] ? 0 : -1;
}

static int sub_connect(const sub_server *sv)
{
	struct addrinfo hints, *ai = NULL, *a;
	int fd = -1;
	memset(&hints, 0, sizeof hints);
	hints.ai_family = AF_UNSPEC;
	hints.ai_socktype = SOCK_STREAM;
	if (getaddrinfo(sv->host, sv->port, &hints, &ai) != 0)
		return -1;
	for (a = ai; a; a = a->ai_next) {
		fd = socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
		if (fd < 0)
			continue;
		struct timeval tv = {SUB_IO_TIMEOUT_S, 0};
		setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
		setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
		if (connect(fd, a->ai_addr, a->ai_addrlen) == 0)
			break;
		close(fd);
		fd = -1;
	}
	freeaddrinfo(ai);
	return fd;
}

static int sub_write_all(int fd, const char *p, size_t n)
{
	while (n > 0) {
		ssize_t w = send(fd, p, n, MSG_NOSIGNAL);
		if (w < 0 && errno == EINTR)
			continue;
		if (w <= 0)
			return -1;
		p += w;
		n -= (size_t)w;
	}
	return 0;
}

/* Decodes a chunked body in place; -1 when malformed. */
static int sub_dechunk(char *b, size_t *len)
{
	size_t in = 0, out = 0, n = *len;
	for (;;) {
		char *end = NULL;
		if (in >= n)
			return -1;
		unsigned long sz = strtoul(b + in, &end, 16);
		char *crlf = strstr(b + in, "\r\n");
		if (!crlf || end == b + in)
			return -1;
		in = (size_t)(crlf - b) + 2;
		if (sz == 0)
			break;
		if (sz > n - in)
			return -1;
		memmove(b + out, b + in, sz);
		out += sz;
		in += sz + 2;
	}
	b[out] = '\0';
	*len = out;
	return 0;
}

/* One request on a new connection (Connection: close). r->status 0 on a network error. */
static void sub_http(const sub_server *sv, const char *method, const char *path, const char *ctype,
		     const char *body, size_t blen, sub_response *r)
{
	char head[1024];
	char *buf = NULL;
	size_t len = 0, cap = 0;
	memset(r, 0, sizeof *r);
	int fd = sub_connect(sv);
	if (fd < 0)
		return;
	int hn = snprintf(head, sizeof head,
			  "%s %s%s HTTP/1.1\r\nHost: %s:%s\r\nUser-Agent: drilldyn-submit\r\n"
			  "Accept: */*\r\nConnection: close\r\n%s%s%s%s%s%s"
			  "Content-Length: %zu\r\n\r\n",
			  method, sv->prefix, path, sv->host, sv->port, ctype ? "Content-Type: " : "",
			  ctype ? ctype : "", ctype ? "\r\n" : "", sv->key[0] ? "Authorization: Bearer " : "",
			  sv->key, sv->key[0] ? "\r\n" : "", blen);
	if (hn <= 0 || (size_t)hn >= sizeof head || sub_write_all(fd, head, (size_t)hn) != 0 ||
	    (blen && sub_write_all(fd, body, blen) != 0))
		goto out;
	for (;;) {
		if (cap - len < 65536) {
			size_t nc = cap ? cap * 2 : 131072;
			if (nc > SUB_MAX_RESPONSE + 1)
				nc = SUB_MAX_RESPONSE + 1;
			if (nc <= len + 1)
				goto out;
			char *nb = realloc(buf, nc);
			if (!nb)
				goto out;
			buf = nb;
			cap = nc;
		}
		ssize_t n = recv(fd, buf + len, cap - len - 1, 0);
		if (n < 0 && errno == EINTR)
			continue;
		if (n < 0)
			goto out;
		if (n == 0)
			break;
		len += (size_t)n;
	}
	if (!buf)
		goto out;
	buf[len] = '\0';
	char *eoh = strstr(buf, "\r\n\r\n");
	if (!eoh || eoh - buf > SUB_MAX_HEADER || strncmp(buf, "HTTP/1.", 7) != 0)
		goto out;
	*eoh = '\0';
	int status = (int)strtol(buf + 9, NULL, 10);
	int chunked = 0;
	long long clen = -1;
	for (char *l = strstr(buf, "\r\n"); l && *l; l = strstr(l, "\r\n")) {
		l += 2;
		if (strncasecmp(l, "Retry-After:", 12) == 0)
			r->retry_after = strtod(l + 12, NULL);
		else if (strncasecmp(l, "Transfer-Encoding:", 18) == 0 && strstr(l, "chunked"))
			chunked = 1;
		else if (strncasecmp(l, "Content-Length:", 15) == 0)
			clen = strtoll(l + 15, NULL, 10);
	}
	size_t blen2 = len - (size_t)(eoh + 4 - buf);
	memmove(buf, eoh + 4, blen2);
	buf[blen2] = '\0';
	if (chunked && sub_dechunk(buf, &blen2) != 0)
		goto out;
	if (!chunked && clen >= 0 && (size_t)clen != blen2)
		goto out; /* cut mid-answer: a network error */
	r->status = status;
	r->body = buf;
	r->len = blen2;
	buf = NULL;
out:
	free(buf);
	close(fd);
}

/* Like sub_http, retried (network errors, 503, 429) until deadline. */
static void sub_http_retry(const sub_server *sv, const char *method, const char *path, const char *ctype,
			   const char *body, size_t blen, double deadline, sub_response *r)
{
	double backoff = 0.5;
	for (;;) {
		sub_http(sv, method, path, ctype, body, blen, r);
		if (r->status != 0 && r->status != 503 && r->status != 429 && r->status != 502 &&
		    r->status != 504)
			return;
		double wait = r->retry_after > 0 ? r->retry_after : backoff;
		if (sub_now() + wait > deadline)
			return;
		if (r->status)
			sub_msg("%s %s: %d, retrying in %.1f s", method, path, r->status, wait);
		else
			sub_msg("%s %s: cannot reach %s:%s (%s), retrying in %.1f s", method, path, sv->host,
				sv->port, strerror(errno), wait);
		free(r->body);
		memset(r, 0, sizeof *r);
		sub_sleep(wait);
		backoff = backoff * 2 > SUB_MAX_BACKOFF_S ? SUB_MAX_BACKOFF_S : backoff * 2;
	}
}

static int sub_write_file(const char *dir, const char *name, const char *data, size_t n)
{
	char path[4096], tmp[4200];
	snprintf(path, sizeof path, "%s/%s", dir, name);
	snprintf(tmp, sizeof tmp, "%s.tmp", path);
	FILE *f = fopen(tmp, "wb");
	if (!f)
		return -1;
	int bad = fwrite(data, 1, n, f) != n;
	bad |= fclose(f) != 0;
	if (bad || rename(tmp, path) != 0) {
		unlink(tmp);
		return -1;
	}
	return 0;
}

static char *sub_read_file(const char *path, size_t *len)
{
	FILE *f = fopen(path, "rb");
	char *buf = NULL;
	if (!f)
		return NULL;
	buf = malloc(SUB_MAX_FILE + 1);
	size_t n = buf ? fread(buf, 1, SUB_MAX_FILE + 1, f) : 0;
	if (!buf || ferror(f) || n > SUB_MAX_FILE) {
		free(buf);
		buf = NULL;
	} else {
		buf[n] = '\0';
		*len = n;
	}
	fclose(f);
	return buf;
}

static const char *sub_error_text(const sub_response *r, char *buf, size_t cap)
{
	json_error_t je;
	json_t *o = r->body ? json_loads(r->body, 0, &je) : NULL;
	json_t *e = json_object_get(o, "error");
	const char *m = json_string_value(json_object_get(e, "message"));
	const char *p = json_string_value(json_object_get(e, "path"));
	snprintf(buf, cap, "%d %s%s%s%s", r->status, m ? m : (r->body ? r->body : ""), p ? " (at " : "",
		 p ? p : "", p ? ")" : "");
	json_decref(o);
	return buf;
}

static void usage(FILE *to)
{
	fprintf(to, "usage: drilldyn-submit [options] FILE       submit a job or batch file and wait\n"
		    "       drilldyn-submit [options] --resume   continue watching what --out holds\n"
		    "  FILE               a job request {kind, model, params}, a batch {\"jobs\": [...]}\n"
		    "                     or {\"base\", \"sweep_csv\"}; with --sweep, FILE is the base\n"
		    "  --sweep CSV        a sweep file: header of request paths, one row per case\n"
		    "  --server URL       http://HOST:PORT (default $DRILLDYN_URL or http://127.0.0.1:8080)\n"
		    "  --key KEY          API key (default $DRILLDYN_KEY)\n"
		    "  --out DIR          where results go (default ./drilldyn-results)\n"
		    "  --all-results      for a batch, also fetch every case's result JSON\n"
		    "  --timeout S        give up after S seconds (default 86400)\n"
		    "  --no-wait          submit, record the id, and exit\n"
		    "Exit status: 0 all succeeded, 1 some job failed or was cancelled, 2 usage or\n"
		    "refused request, 3 gave up (timeout or server unreachable).\n");
}

/* Writes the result files of a finished job or batch. Returns 0 when all succeeded. */
static int sub_fetch_results(const sub_server *sv, const char *out, int batch, const char *id, json_t *final,
			     int all_results, double deadline)
{
	char path[256], name[256];
	sub_response r;
	int bad = 0;
	if (!batch) {
		const char *status = json_string_value(json_object_get(final, "status"));
		if (!status || strcmp(status, "succeeded") != 0)
			return 1;
		snprintf(path, sizeof path, "/api/v1/jobs/%s/result", id);
		sub_http_retry(sv, "GET", path, NULL, NULL, 0, deadline, &r);
		snprintf(name, sizeof name, "%s.json", id);
		if (r.status != 200 || sub_write_file(out, name, r.body, r.len) != 0)
			bad = 1;
		free(r.body);
		snprintf(path, sizeof path, "/api/v1/jobs/%s/result?format=csv", id);
		sub_http_retry(sv, "GET", path, NULL, NULL, 0, deadline, &r);
		snprintf(name, sizeof name, "%s.csv", id);
		if (r.status == 200)
			bad |= sub_write_file(out, name, r.body, r.len) != 0;
		free(r.body);
		return bad;
	}
	snprintf(path, sizeof path, "/api/v1/batches/%s?format=csv", id);
	sub_http_retry(sv, "GET", path, NULL, NULL, 0, deadline, &r);
	if (r.status != 200 || sub_write_file(out, "summary.csv", r.body, r.len) != 0)
		bad = 1;
	free(r.body);
	char *text = json_dumps(final, JSON_INDENT(1));
	if (!text || sub_write_file(out, "batch.json", text, strlen(text)) != 0)
		bad = 1;
	free(text);
	json_t *jobs = json_object_get(final, "jobs");
	size_t i;
	json_t *j;
	json_array_foreach(jobs, i, j)
	{
		const char *st = json_string_value(json_object_get(j, "status"));
		if (!st || strcmp(st, "succeeded") != 0) {
			bad = 1;
			continue;
		}
		if (!all_results)
			continue;
		const char *jid = json_string_value(json_object_get(j, "id"));
		snprintf(name, sizeof name, "case-%05zu-%s.json", i, jid);
		snprintf(path, sizeof path, "/api/v1/jobs/%s/result", jid);
		sub_http_retry(sv, "GET", path, NULL, NULL, 0, deadline, &r);
		if (r.status != 200 || sub_write_file(out, name, r.body, r.len) != 0)
			bad = 1;
		free(r.body);
	}
	return bad;
}

/* The command line. */
typedef struct {
	const char *file, *sweep, *out, *url, *key;
	double timeout;
	int all_results, no_wait, resume;
} sub_options;

/* Parses argv into o (over its defaults). -1 to go on, or the exit status: 0 after --help,
 * 2 for a usage error (said on stderr). */
static int sub_args(int argc, char **argv, sub_options *o)
{
	for (int i = 1; i < argc; i++) {
		const char *a = argv[i];
		int more = i + 1 < argc;
		if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
			usage(stdout);
			return 0;
		} else if (strcmp(a, "--server") == 0 && more) {
			o->url = argv[++i];
		} else if (strcmp(a, "--key") == 0 && more) {
			o->key = argv[++i];
		} else if (strcmp(a, "--out") == 0 && more) {
			o->out = argv[++i];
		} else if (strcmp(a, "--sweep") == 0 && more) {
			o->sweep = argv[++i];
		} else if (strcmp(a, "--timeout") == 0 && more) {
			char *end = NULL;
			o->timeout = strtod(argv[++i], &end);
			if (!end || *end || !(o->timeout > 0)) {
				sub_msg("--timeout needs a number of seconds");
				return 2;
			}
		} else if (strcmp(a, "--all-results") == 0) {
			o->all_results = 1;
		} else if (strcmp(a, "--no-wait") == 0) {
			o->no_wait = 1;
		} else if (strcmp(a, "--resume") == 0) {
			o->resume = 1;
		} else if (a[0] == '-' || o->file) {
			sub_msg("unexpected argument \"%s\" (try --help)", a);
			return 2;
		} else {
			o->file = a;
		}
	}
	if (!o->file && !o->resume) {
		usage(stderr);
		return 2;
	}
	return -1;
}

/* --resume: the id and kind of the submission OUT/submission.json records. 0, or 2. */
static int sub_resume(const char *out, char id[64], int *batch)
{
	char p[4200];
	json_error_t je;
	snprintf(p, sizeof p, "%s/submission.json", out);
	json_t *s = json_load_file(p, 0, &je);
	const char *sid = json_string_value(json_object_get(s, "id"));
	if (!sid || strlen(sid) >= 64) {
		sub_msg("%s: no submission to resume", p);
		json_decref(s);
		return 2;
	}
	snprintf(id, 64, "%s", sid);
	*batch = json_is_true(json_object_get(s, "batch"));
	json_decref(s);
	sub_msg("resuming %s %s", *batch ? "batch" : "job", id);
	return 0;
}

/* Reads the request (and the --sweep table over it), submits it as a job or a batch, records
 * it in OUT/submission.json and prints its id on stdout. 0 with id and *batch set, or the
 * exit status: 2 unreadable or refused, 3 no answer. */
static int sub_submit(const sub_server *sv, const sub_options *o, double deadline, char id[64],
		      int *batch)
{
	int result = 3;
	size_t blen = 0;
	json_error_t je;
	sub_response r;
	char errbuf[700];
	json_t *req = NULL;
	char *body = sub_read_file(o->file, &blen);

	memset(&r, 0, sizeof r);
	if (!body) {
		sub_msg("cannot read %s (or larger than %u bytes)", o->file, SUB_MAX_FILE);
		return 2;
	}
	req = json_loadb(body, blen, 0, &je);
	if (!json_is_object(req)) {
		sub_msg("%s:%d: not a JSON object: %s", o->file, je.line, je.text);
		result = 2;
		goto out;
	}
	if (o->sweep) {
		size_t sl = 0;
		char *csv = sub_read_file(o->sweep, &sl);
		if (!csv) {
			sub_msg("cannot read %s", o->sweep);
			result = 2;
			goto out;
		}
		json_t *b = json_pack("{s:O, s:s%}", "base", req, "sweep_csv", csv, sl);
		free(csv);
		json_decref(req);
		req = b;
		free(body);
		body = json_dumps(req, JSON_COMPACT);
		blen = body ? strlen(body) : 0;
	}
	*batch = json_object_get(req, "jobs") || json_object_get(req, "sweep_csv");
	sub_http_retry(sv, "POST", *batch ? "/api/v1/batches" : "/api/v1/jobs", "application/json",
		       body, blen, deadline, &r);
	if (r.status != 200 && r.status != 201) {
		if (r.status)
			sub_msg("refused: %s", sub_error_text(&r, errbuf, sizeof errbuf));
		else
			sub_msg("gave up: the server did not answer");
		result = r.status ? 2 : 3;
		goto out;
	}
	json_t *a = json_loads(r.body, 0, &je);
	const char *sid = json_string_value(json_object_get(a, "id"));
	if (!sid || strlen(sid) >= 64) {
		sub_msg("the server's answer has no id");
		json_decref(a);
		goto out;
	}
	snprintf(id, 64, "%s", sid);
	json_decref(a);
	json_t *s = json_pack("{s:s, s:b, s:s}", "id", id, "batch", *batch, "server",
			      o->url ? o->url : "http://127.0.0.1:8080");
	char *st = s ? json_dumps(s, JSON_INDENT(1)) : NULL;
	json_decref(s);
	if (!st || sub_write_file(o->out, "submission.json", st, strlen(st)) != 0)
		sub_msg("warning: cannot write %s/submission.json", o->out);
	free(st);
	printf("%s %s\n", *batch ? "batch" : "job", id);
	fflush(stdout);
	result = 0;
out:
	json_decref(req);
	free(r.body);
	free(body);
	return result;
}

/* Progress on stderr: a job's state, or a batch's counts. */
static void sub_progress(const char *id, int batch, const json_t *now)
{
	const char *status = json_string_value(json_object_get(now, "status"));
	double progress = json_number_value(json_object_get(now, "progress"));
	if (!batch) {
		fprintf(stderr, "%s %s %5.1f%%\n", id, status ? status : "?", 100 * progress);
		return;
	}
	json_t *c = json_object_get(now, "counts");
	fprintf(stderr, "%s %s %5.1f%% queued %lld running %lld done %lld failed %lld\n", id,
		status ? status : "?", 100 * progress,
		(long long)json_integer_value(json_object_get(c, "queued")),
		(long long)json_integer_value(json_object_get(c, "running")),
		(long long)json_integer_value(json_object_get(c, "succeeded")),
		(long long)(json_integer_value(json_object_get(c, "failed")) +
			    json_integer_value(json_object_get(c, "cancelled"))));
}

/* Watches the job or batch id until it ends (?wait holds a job's answer until it ends;
 * batches are polled), with progress on stderr. 0 with *final its last state (new
 * reference), or the exit status: 2 no such id, 3 no answer or --timeout passed. */
static int sub_watch(const sub_server *sv, const char *id, int batch, double deadline,
		     json_t **final)
{
	char path[256], errbuf[700];
	double last_print = 0, poll = 0.5;
	json_error_t je;
	sub_response r;
	int result = 3;

	memset(&r, 0, sizeof r);
	for (;;) {
		if (batch)
			snprintf(path, sizeof path, "/api/v1/batches/%s", id);
		else
			snprintf(path, sizeof path, "/api/v1/jobs/%s?wait=20", id);
		sub_http_retry(sv, "GET", path, NULL, NULL, 0, deadline, &r);
		if (r.status != 200) {
			if (r.status)
				sub_msg("%s: %s", id, sub_error_text(&r, errbuf, sizeof errbuf));
			else
				sub_msg("gave up watching %s: the server did not answer", id);
			result = r.status == 404 ? 2 : 3;
			goto out;
		}
		json_decref(*final);
		*final = json_loads(r.body, 0, &je);
		free(r.body);
		r.body = NULL;
		const char *status = json_string_value(json_object_get(*final, "status"));
		int ended = status && (strcmp(status, "succeeded") == 0 || strcmp(status, "failed") == 0 ||
				       strcmp(status, "cancelled") == 0);
		if (ended || sub_now() - last_print >= 2) {
			last_print = sub_now();
			sub_progress(id, batch, *final);
		}
		if (ended)
			break;
		if (sub_now() > deadline) {
			sub_msg("gave up: %s still %s after --timeout", id, status ? status : "?");
			goto out;
		}
		if (batch) {
			sub_sleep(poll);
			poll = poll * 1.5 > 5 ? 5 : poll * 1.5;
		}
	}
	result = 0;
out:
	free(r.body);
	return result;
}

int main(int argc, char **argv)
{
	sub_server sv;
	sub_options o = {.out = "drilldyn-results", .url = getenv("DRILLDYN_URL"),
			 .key = getenv("DRILLDYN_KEY"), .timeout = 86400};
	json_t *final = NULL;
	char id[64] = "";
	int batch = 0;

	memset(&sv, 0, sizeof sv);
	signal(SIGPIPE, SIG_IGN);
	int result = sub_args(argc, argv, &o);
	if (result >= 0)
		return result;
	if (sub_parse_url(&sv, o.url ? o.url : "http://127.0.0.1:8080") != 0) {
		sub_msg("--server must look like http://HOST:PORT");
		return 2;
	}
	if (o.key)
		snprintf(sv.key, sizeof sv.key, "%s", o.key);
	double deadline = sub_now() + o.timeout;
	if (mkdir(o.out, 0755) != 0 && errno != EEXIST) {
		sub_msg("cannot create %s: %s", o.out, strerror(errno));
		return 2;
	}
	result = o.resume ? sub_resume(o.out, id, &batch) : sub_submit(&sv, &o, deadline, id, &batch);
	if (result != 0 || (o.no_wait && !o.resume))
		goto out;
	result = sub_watch(&sv, id, batch, deadline, &final);
	if (result != 0)
		goto out;
	int bad = sub_fetch_results(&sv, o.out, batch, id, final, o.all_results, deadline);
	if (!batch && bad) {
		json_t *e = json_object_get(final, "error");
		sub_msg("job %s %s: %s", id, json_string_value(json_object_get(final, "status")),
			e ? json_string_value(json_object_get(e, "message")) : "no result");
	}
	printf("results in %s\n", o.out);
	result = bad ? 1 : 0;
out:
	json_decref(final);
	return result;
}
