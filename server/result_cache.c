/* server/result_cache.c: hot results served from memory (issue 18): an LRU of ready MHD
 * responses (body and headers built once) by job id, with a byte cap, and their ETag.
 *
 * A succeeded job's result never changes, so its ETag is "<job id>.<api version>.<variant>":
 * known without reading the result (If-None-Match -> 304 costs one job lookup on a miss and
 * nothing on a hit), and a new engine version is a new tag. MHD responses are reference
 * counted under their own lock, so one cached response is queued on any number of
 * connections at once; an evicted one is freed when its last answer is written. */
#include "http_int.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

typedef struct rc_entry {
	char key[48]; /* job id + variant */
	char etag[SRV_MAX_ETAG];
	struct MHD_Response *ok, *not_modified;
	size_t bytes;
	int fd_backed;		      /* its body is a memfd (counted in nfd) */
	struct rc_entry *prev, *next; /* LRU: head is the most recent */
	struct rc_entry *chain;	      /* hash bucket */
} rc_entry;

struct http_rcache {
	pthread_mutex_t lock;
	rc_entry *bucket[SRV_RESULT_CACHE_BUCKETS];
	rc_entry *head, *tail;
	size_t bytes, cap;
	atomic_int nfd; /* memfd bodies alive (at most SRV_RESULT_CACHE_FDS) */
};

static unsigned rc_hash(const char *s)
{
	unsigned h = 2166136261u; /* FNV-1a: a bucket index, not a digest */
	for (; *s; s++)
		h = (h ^ (unsigned char)*s) * 16777619u;
	return h % SRV_RESULT_CACHE_BUCKETS;
}

http_rcache *http_rcache_alloc(size_t cap)
{
	http_rcache *rc = calloc(1, sizeof *rc);
	if (!rc)
		return NULL;
	pthread_mutex_init(&rc->lock, NULL);
	rc->cap = cap;
	return rc;
}

static void rc_unlink(http_rcache *rc, rc_entry *e)
{
	if (e->prev)
		e->prev->next = e->next;
	else
		rc->head = e->next;
	if (e->next)
		e->next->prev = e->prev;
	else
		rc->tail = e->prev;
	e->prev = e->next = NULL;
}

static void rc_push_front(http_rcache *rc, rc_entry *e)
{
	e->prev = NULL;
	e->next = rc->head;
	if (rc->head)
		rc->head->prev = e;
	rc->head = e;
	if (!rc->tail)
		rc->tail = e;
}

static void rc_drop(http_rcache *rc, rc_entry *e)
{
	rc_entry **pp = &rc->bucket[rc_hash(e->key)];
	while (*pp && *pp != e)
		pp = &(*pp)->chain;
	if (*pp)
		*pp = e->chain;
	rc_unlink(rc, e);
	rc->bytes -= e->bytes;
	if (e->fd_backed)
		atomic_fetch_sub(&rc->nfd, 1);
	MHD_destroy_response(e->ok);
	MHD_destroy_response(e->not_modified);
	free(e);
}

void http_rcache_free(http_rcache *rc)
{
	if (!rc)
		return;
	while (rc->head)
		rc_drop(rc, rc->head);
	pthread_mutex_destroy(&rc->lock);
	free(rc);
}

void http_result_etag(const char *job_id, const char *variant, char *out, size_t cap)
{
	int n = snprintf(out, cap, "\"%s.%s.%s\"", job_id, api_version(), variant);
	/* an entity tag holds no blanks or quotes (RFC 9110 8.8.3): the version's become '_' */
	for (int i = 1; n > 0 && i < n - 1 && (size_t)i < cap - 1; i++)
		if ((unsigned char)out[i] <= 0x20 || out[i] == '"' || out[i] == 0x7f)
			out[i] = '_';
}

int http_etag_matches(struct MHD_Connection *c, const char *etag)
{
	const char *inm = MHD_lookup_connection_value(c, MHD_HEADER_KIND, MHD_HTTP_HEADER_IF_NONE_MATCH);
	if (!inm)
		return 0;
	/* RFC 9110 13.1.2: "*" or a list of tags, compared weakly (W/ ignored) */
	size_t n = strlen(etag);
	for (const char *s = inm; *s;) {
		while (*s == ' ' || *s == '\t' || *s == ',')
			s++;
		if (*s == '*')
			return 1;
		if (s[0] == 'W' && s[1] == '/')
			s += 2;
		if (strncmp(s, etag, n) == 0 && (s[n] == '\0' || s[n] == ',' || s[n] == ' ' || s[n] == '\t'))
			return 1;
		while (*s && *s != ',')
			s++;
	}
	return 0;
}

/* The headers of a result answer: the API's, but revalidated (no-cache) instead of
 * no-store, so that a client keeps it and asks with If-None-Match. */
static void rc_headers(struct MHD_Response *r, const char *content_type, const char *etag)
{
	http_headers(r, content_type, 1);
	MHD_del_response_header(r, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
	MHD_add_response_header(r, MHD_HTTP_HEADER_CACHE_CONTROL, "private, no-cache");
	MHD_add_response_header(r, MHD_HTTP_HEADER_ETAG, etag);
}

/* A cached body as an anonymous memory file (memfd): MHD sends it with sendfile, as nginx does a
 * static file, instead of copying it from user memory on every answer (a fifth of the CPU of a
 * hot GET in perf). The fd is the response's (closed with it); body is freed. NULL: keep the
 * buffer (the caller makes a response from memory). */
static struct MHD_Response *rc_fd_response(char *body, size_t len)
{
	int fd = memfd_create("drilldyn-result", MFD_CLOEXEC);
	if (fd < 0)
		return NULL;
	size_t off = 0;
	while (off < len) {
		ssize_t w = write(fd, body + off, len - off);
		if (w <= 0) {
			close(fd);
			return NULL;
		}
		off += (size_t)w;
	}
	struct MHD_Response *r = MHD_create_response_from_fd(len, fd);
	if (!r) {
		close(fd);
		return NULL;
	}
	free(body);
	return r;
}

/* Queues r (a shared response) as q's answer. */
static enum MHD_Result rc_queue(struct MHD_Connection *c, req *q, int status, struct MHD_Response *r)
{
	enum MHD_Result ret = MHD_queue_response(c, (unsigned)status, r);
	q->status = status;
	q->phase = P_DONE;
	return ret;
}

/* A cached answer fits q when it needs no header of its own (CORS, Connection: close). */
static int rc_fits(const req *q)
{
	return !q->origin[0] && !q->close && q->retry_after == 0;
}

int http_rcache_answer(struct MHD_Connection *c, req *q, const char *variant, enum MHD_Result *ret)
{
	http_rcache *rc = q->h->rcache;
	char key[48];
	int found = 0;
	if (!rc || !rc_fits(q))
		return 0;
	snprintf(key, sizeof key, "%s/%s", q->id, variant);
	pthread_mutex_lock(&rc->lock);
	rc_entry *e = rc->bucket[rc_hash(key)];
	while (e && strcmp(e->key, key) != 0)
		e = e->chain;
	if (e) {
		rc_unlink(rc, e);
		rc_push_front(rc, e);
		int nm = http_etag_matches(c, e->etag);
		/* queued under the lock: MHD takes its reference before an eviction can drop ours
		 * (MHD 0.9 has no public way to take one) */
		*ret = rc_queue(c, q, nm ? 304 : 200, nm ? e->not_modified : e->ok);
		found = 1;
	}
	pthread_mutex_unlock(&rc->lock);
	return found;
}

enum MHD_Result http_rcache_send(struct MHD_Connection *c, req *q, const char *variant,
				 const char *content_type, char *body, size_t len)
{
	http_rcache *rc = q->h->rcache;
	char etag[SRV_MAX_ETAG];
	http_result_etag(q->id, variant, etag, sizeof etag);
	int keep = rc_fits(q) && rc && len <= SRV_RESULT_CACHE_MAX_ENTRY && len <= rc->cap;
	/* a memfd for a body worth sending with sendfile, while few enough are open */
	int fd_backed = keep && len >= SRV_RESULT_CACHE_FD_MIN &&
			atomic_fetch_add(&rc->nfd, 1) < SRV_RESULT_CACHE_FDS;
	if (keep && len >= SRV_RESULT_CACHE_FD_MIN && !fd_backed)
		atomic_fetch_sub(&rc->nfd, 1);
	struct MHD_Response *ok = fd_backed ? rc_fd_response(body, len) : NULL;
	if (fd_backed && !ok) {
		atomic_fetch_sub(&rc->nfd, 1);
		fd_backed = 0;
	}
	if (!ok)
		ok = MHD_create_response_from_buffer(len, body, MHD_RESPMEM_MUST_FREE);
	if (!ok) {
		free(body);
		return MHD_NO;
	}
	rc_headers(ok, content_type, etag);
	int nm_status = http_etag_matches(c, etag) ? 304 : 200;
	if (!keep) {
		/* answered once, not kept: the per-request headers of http_send */
		if (q->origin[0]) {
			MHD_add_response_header(ok, "Access-Control-Allow-Origin", q->origin);
			MHD_add_response_header(ok, "Vary", "Origin");
		}
		if (q->close)
			MHD_add_response_header(ok, "Connection", "close");
		struct MHD_Response *r = ok;
		if (nm_status == 304 && (r = MHD_create_response_from_buffer(0, (void *)"",
									     MHD_RESPMEM_PERSISTENT)))
			rc_headers(r, content_type, etag);
		enum MHD_Result ret = rc_queue(c, q, r ? nm_status : 200, r ? r : ok);
		if (r && r != ok)
			MHD_destroy_response(r);
		MHD_destroy_response(ok);
		return ret;
	}
	rc_entry *e = calloc(1, sizeof *e);
	struct MHD_Response *nm = MHD_create_response_from_buffer(0, (void *)"", MHD_RESPMEM_PERSISTENT);
	if (!e || !nm) {
		free(e);
		if (nm)
			MHD_destroy_response(nm);
		if (fd_backed)
			atomic_fetch_sub(&rc->nfd, 1); /* closed with ok once it is sent */
		enum MHD_Result ret = rc_queue(c, q, 200, ok);
		MHD_destroy_response(ok);
		return ret;
	}
	rc_headers(nm, content_type, etag);
	snprintf(e->key, sizeof e->key, "%s/%s", q->id, variant);
	snprintf(e->etag, sizeof e->etag, "%s", etag);
	e->ok = ok;
	e->fd_backed = fd_backed;
	e->not_modified = nm;
	e->bytes = len + sizeof *e;
	enum MHD_Result ret = rc_queue(c, q, nm_status, nm_status == 304 ? nm : ok);
	pthread_mutex_lock(&rc->lock);
	rc_entry *old = rc->bucket[rc_hash(e->key)];
	while (old && strcmp(old->key, e->key) != 0)
		old = old->chain;
	if (old)
		rc_drop(rc, old); /* two misses raced: the newer copy stays */
	e->chain = rc->bucket[rc_hash(e->key)];
	rc->bucket[rc_hash(e->key)] = e;
	rc_push_front(rc, e);
	rc->bytes += e->bytes;
	while (rc->bytes > rc->cap && rc->tail && rc->tail != e)
		rc_drop(rc, rc->tail);
	pthread_mutex_unlock(&rc->lock);
	return ret;
}
