/* server/routes.c: the route table of the public contract (DESIGN 5.3): each row names its
 * methods, path pattern, the role a key needs, what it does with a body and its handler.
 * Routing, 405 with Allow, OPTIONS, body media types and caps, roles and dispatch all read
 * this table; nothing else in server/ knows the paths.
 *
 * How to add a route:
 * 1. Write its handler, enum MHD_Result h(struct MHD_Connection *c, req *q), in the file of
 *    its subsystem (jobs.c, access.c, uploads.c, metrics.c, or here for a small one), with
 *    its declaration in http_int.h. It finds the path's {id} in q->id, a JSON body (complete,
 *    within the cap) in q->body/q->len, the caller's key in q->key_id, and answers with
 *    http_send/http_json/http_jsonv or an error with http_error/http_fail (status codes come
 *    from status.c's table: add a new error code there).
 * 2. Add one row below: methods ("GET, HEAD" for reads: MHD sends no body for HEAD), the
 *    pattern (literal segments; {id} is a segment of 1 to 39 lowercase letters and digits;
 *    "{static}" the dashboard's files), the least role (HTTP_ROLE_NONE needs no key even
 *    when auth is on), the body kind (HTTP_BODY_NONE, HTTP_BODY_JSON with its cap from
 *    limits.h and the words the 415 uses, HTTP_BODY_UPLOAD capped by upload_max), the
 *    handler. Rows of one pattern sit together, reads first: their methods, in row order,
 *    are the Allow header of 405 and OPTIONS.
 * 3. Add the path to tests/http/test_routes.py's table (Allow, role, cap) and a test of
 *    what the handler answers.
 *
 * Decision where DESIGN is silent: a path whose {id} is not an id is 404, like any unknown
 * path, before the method is looked at. */
#include "http_int.h"

#include <stdio.h>
#include <string.h>

static enum MHD_Result http_kinds(struct MHD_Connection *c, req *q);
static enum MHD_Result http_health(struct MHD_Connection *c, req *q);
static enum MHD_Result http_units(struct MHD_Connection *c, req *q);
static enum MHD_Result http_openapi(struct MHD_Connection *c, req *q);
static enum MHD_Result http_job_request(struct MHD_Connection *c, req *q);
static enum MHD_Result http_static(struct MHD_Connection *c, req *q);

#define NONE HTTP_BODY_NONE, 0, NULL
const http_route http_routes[] = {
	/* methods, pattern, role, body kind, body cap, what the 415 asks for, handler */
	{"GET, HEAD", "/api/v1/jobs", HTTP_ROLE_READ, NONE, http_list},
	{"POST", "/api/v1/jobs", HTTP_ROLE_SUBMIT, HTTP_BODY_JSON, SRV_MAX_JSON_BODY, "the job request",
	 http_submit},
	{"GET, HEAD", "/api/v1/jobs/{id}", HTTP_ROLE_READ, NONE, http_job_get},
	{"DELETE", "/api/v1/jobs/{id}", HTTP_ROLE_SUBMIT, NONE, http_cancel},
	{"GET, HEAD", "/api/v1/jobs/{id}/result", HTTP_ROLE_READ, NONE, http_result},
	{"GET, HEAD", "/api/v1/jobs/{id}/request", HTTP_ROLE_READ, NONE, http_job_request},
	{"POST", "/api/v1/uploads", HTTP_ROLE_SUBMIT, HTTP_BODY_UPLOAD, 0, NULL, http_upload_finish},
	{"GET, HEAD", "/api/v1/batches", HTTP_ROLE_READ, NONE, http_batch_list},
	{"POST", "/api/v1/batches", HTTP_ROLE_SUBMIT, HTTP_BODY_JSON, SRV_MAX_BATCH_BODY, "the batch",
	 http_batch_submit},
	{"GET, HEAD", "/api/v1/batches/{id}", HTTP_ROLE_READ, NONE, http_batch_get},
	{"DELETE", "/api/v1/batches/{id}", HTTP_ROLE_SUBMIT, NONE, http_batch_cancel},
	{"GET, HEAD", "/api/v1/kinds", HTTP_ROLE_NONE, NONE, http_kinds},
	{"GET, HEAD", "/api/v1/health", HTTP_ROLE_NONE, NONE, http_health},
	{"GET, HEAD", "/api/v1/units", HTTP_ROLE_NONE, NONE, http_units},
	{"GET, HEAD", "/api/v1/openapi.json", HTTP_ROLE_NONE, NONE, http_openapi},
	{"GET, HEAD", "/metrics", HTTP_ROLE_READ, NONE, http_metrics},
	{"GET, HEAD", "/api/v1/keys", HTTP_ROLE_ADMIN, NONE, http_keys_list},
	{"POST", "/api/v1/keys", HTTP_ROLE_ADMIN, HTTP_BODY_JSON, SRV_MAX_JSON_BODY, "the request",
	 http_key_create},
	{"DELETE", "/api/v1/keys/{id}", HTTP_ROLE_ADMIN, NONE, http_key_revoke},
	{"GET, HEAD", "{static}", HTTP_ROLE_NONE, NONE, http_static},
};
#undef NONE
const int http_nroutes = (int)(sizeof http_routes / sizeof http_routes[0]);

/* ---- Matching ------------------------------------------------------------------------------ */

/* 1 when path matches pattern; the {id} segment, if any, is copied to id. */
static int http_pattern_match(const char *pattern, const char *path, char id[40])
{
	if (strcmp(pattern, "{static}") == 0)
		return srv_static_find(path) != NULL;
	const char *p = pattern, *u = path;
	while (*p) {
		if (strncmp(p, "{id}", 4) == 0) {
			size_t n = strcspn(u, "/");
			if (!http_valid_id(u, n))
				return 0;
			memcpy(id, u, n);
			id[n] = '\0';
			p += 4;
			u += n;
		} else if (*p++ != *u++) {
			return 0;
		}
	}
	return *u == '\0';
}

int http_method_ok(const char *methods, const char *method)
{
	size_t n = strlen(method);
	if (n == 0)
		return 0; /* strstr would find "" everywhere */
	for (const char *p = methods; (p = strstr(p, method)) != NULL; p += n)
		if ((p == methods || p[-1] == ' ') && (p[n] == ',' || p[n] == '\0'))
			return 1;
	return 0;
}

void http_route_find(req *q)
{
	const char *pattern = NULL;
	q->route = NULL;
	q->allow[0] = '\0';
	q->api = 1;
	for (int i = 0; i < http_nroutes && !pattern; i++)
		if (http_pattern_match(http_routes[i].pattern, q->path, q->id))
			pattern = http_routes[i].pattern;
	if (!pattern)
		return;
	q->api = strcmp(pattern, "{static}") != 0;
	for (int i = 0; i < http_nroutes; i++) {
		const http_route *r = &http_routes[i];
		if (strcmp(r->pattern, pattern) != 0)
			continue;
		size_t used = strlen(q->allow); /* every pattern's methods fit: test_routes.py */
		snprintf(q->allow + used, sizeof q->allow - used, "%s%s", used ? ", " : "", r->methods);
		if (!q->route && http_method_ok(r->methods, q->method))
			q->route = r;
	}
}

size_t http_json_cap(const req *q)
{
	return q->route && q->route->body == HTTP_BODY_JSON ? q->route->body_cap : 0;
}

/* ---- Small handlers ------------------------------------------------------------------------ */

static enum MHD_Result http_kinds(struct MHD_Connection *c, req *q)
{
	const char *k = api_kinds_json();
	return http_send(c, q, 200, "application/json", (char *)k, strlen(k), MHD_RESPMEM_PERSISTENT,
			 NULL);
}

/* The OpenAPI 3.1 document (api/openapi.c), built once from the kind table. */
static enum MHD_Result http_openapi(struct MHD_Connection *c, req *q)
{
	const char *d = api_openapi_json();
	return http_send(c, q, 200, "application/json", (char *)d, strlen(d), MHD_RESPMEM_PERSISTENT, NULL);
}

/* The canonical request a job ran (api_job_prepare's text, stored with the job): kind, model
 * and params with SI numbers and every default filled and named. */
static enum MHD_Result http_job_request(struct MHD_Connection *c, req *q)
{
	store_job j;
	api_error err;
	enum MHD_Result ret;
	int rc = store_job_get(q->h->st, q->id, &j);
	if (rc != STORE_OK) {
		srv_store_error(&err, rc, "job");
		return http_error(c, q, &err, NULL);
	}
	json_t *v = j.canonical ? json_loads(j.canonical, 0, NULL) : NULL;
	if (v)
		ret = http_jsonv(c, q, 200, v);
	else
		ret = http_fail(c, q, "out_of_memory", NULL, "the job's request could not be read");
	store_job_clear(&j);
	return ret;
}

/* The unit table of api/units.c: {"units": [{dimension, name, factor, offset?}],
 * "dimensions": [{dimension, description, si}]}; the dashboard converts with it. */
static enum MHD_Result http_units(struct MHD_Connection *c, req *q)
{
	json_t *t = api_units_table();
	if (!t)
		return http_fail(c, q, "out_of_memory", NULL, "out of memory");
	return http_jsonv(c, q, 200, t);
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
	json_t *o = json_pack("{s:s, s:s, s:s, s:{s:I, s:I, s:I, s:I, s:I, s:i, s:i, s:i}}",
			      "status", q->h->draining ? "draining" : "ok", "version", api_version(),
			      "static", srv_static_complete() ? "ok" : "incomplete", "queue",
			      "queued", (json_int_t)n[JOB_QUEUED], "running",
			      (json_int_t)n[JOB_RUNNING], "succeeded", (json_int_t)n[JOB_SUCCEEDED],
			      "failed", (json_int_t)n[JOB_FAILED], "cancelled",
			      (json_int_t)n[JOB_CANCELLED], "max_queued", q->h->cfg->queue_max,
			      "workers", q->h->cfg->workers, "running_here",
			      srv_workers_running(q->h->ws));
	return http_jsonv(c, q, 200, o);
}

static enum MHD_Result http_static(struct MHD_Connection *c, req *q)
{
	const srv_static_file *f = srv_static_find(q->path);
	if (!f || !f->data)
		return http_fail(c, q, "not_found", NULL, "no such file");
	return http_send(c, q, 200, f->content_type, f->data, f->len, MHD_RESPMEM_PERSISTENT,
			 NULL);
}
