/* server/jobs.c: the handlers of the job and batch routes (DESIGN 5.3): submit (with the
 * per-key quota, the cost cap and ?wait), list, get, result (JSON or CSV), cancel; batches.
 *
 * Decisions where DESIGN is silent:
 * - "cached" describes the answer: true when POST found an identical queued, running or
 *   succeeded job (same api cache key); GET always says false. A failed or cancelled job
 *   is not a cache hit: the same request again makes a new job.
 * - ?wait=S (0 <= S <= 60, fractions allowed) also works on GET /api/v1/jobs/{id}. The
 *   connection is suspended (MHD suspend/resume), never parked on an HTTP thread.
 * - GET /api/v1/jobs answers {"jobs":[...], "next": id | null}; pass next as before= for
 *   the following (older) page. */
#include "http_int.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- The job envelope ----------------------------------------------------------------- */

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

/* ---- Jobs ------------------------------------------------------------------------------ */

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

/* ?wait=S > 0 takes a slot of the wait cap (given back when the request ends: a suspended
 * wait holds no slot of per_ip_limit, and waits have their own caps). 0, or -1 with a 503
 * too_many_waits queued in *ret: checked before anything is queued, so a refused POST
 * leaves no job behind. */
static int http_wait_refused(struct MHD_Connection *c, req *q, double wait_s,
			     enum MHD_Result *ret)
{
	api_error err;
	if (wait_s <= 0 || q->wait_slot)
		return 0;
	int over = http_guard_wait_take(q->h, q->client);
	if (over == 0) {
		q->wait_slot = 1;
		return 0;
	}
	q->retry_after = HTTP_RETRY_AFTER_S;
	srv_error(&err, "too_many_waits", "wait",
		  over == 1 ? "this address already has %d requests waiting (wait_per_ip_limit); "
			      "retry without wait, or later"
			    : "the server already has %d requests waiting (wait_limit); retry "
			      "without wait, or later",
		  over == 1 ? q->h->cfg->wait_per_ip_limit : q->h->cfg->wait_limit);
	*ret = http_error(c, q, &err, NULL);
	return -1;
}

enum MHD_Result http_answer_job(struct MHD_Connection *c, req *q, const char *id,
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

enum MHD_Result http_submit(struct MHD_Connection *c, req *q)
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
	if (http_wait_refused(c, q, wait_s, &ret) != 0)
		return ret;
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
	/* an upload the request names must exist, with the columns it maps, before queueing
	 * (with a shared store it may have been made on another node: fetched here first) */
	int up = srv_upload_ensure(h->st, spec.canonical, h->uploads_dir);
	if (up != STORE_OK && up != STORE_ENOTFOUND) {
		srv_store_error(&err, up, "cannot fetch the upload from the store");
		ret = http_error(c, q, &err, NULL);
		goto out;
	}
	srv_tenant t;
	http_tenant(q, &t);
	/* another key's upload is answered as a missing one (tenancy) */
	if (api_job_check_uploads(&spec, h->uploads_dir, &err) != 0 ||
	    srv_tenant_upload(h->st, &t, spec.canonical, &err) != 0) {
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
	if (srv_budget_check(h->st, &t, spec.cost, 0, &err) != 0) {
		ret = http_tenant_error(c, q, &t, &err);
		goto out;
	}
	int rc = store_job_submit_owned(h->st, t.key_id, spec.cost, spec.kind, spec.cache_key,
					spec.canonical, spec.label, h->cfg->queue_max, &j,
					&existing);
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

enum MHD_Result http_job_get(struct MHD_Connection *c, req *q)
{
	double wait_s = 0;
	enum MHD_Result ret;
	if (http_query_num(c, "wait", 0, SRV_MAX_WAIT_S, &wait_s) < 0)
		return http_fail(c, q, "bad_request", "wait",
				 "wait must be a number of seconds from 0 to 60");
	if (http_tenant_check(c, q, q->id, "job", &ret) != 0 ||
	    http_wait_refused(c, q, wait_s, &ret) != 0)
		return ret;
	return http_answer_job(c, q, q->id, 200, 0, wait_s);
}

enum MHD_Result http_list(struct MHD_Connection *c, req *q)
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
	srv_tenant t;
	http_tenant(q, &t);
	int rc = store_job_list_owned(q->h->st, t.filter, kind, state, before, (int)limit + 1,
				      &jobs, &n);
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

enum MHD_Result http_result(struct MHD_Connection *c, req *q)
{
	store_job j;
	api_error err;
	char *json = NULL, *csv = NULL;
	enum MHD_Result ret;
	const char *format = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "format");

	const char *fullq = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "full");
	if (format && strcmp(format, "json") != 0 && strcmp(format, "csv") != 0)
		return http_fail(c, q, "bad_request", "format", "format must be json or csv");
	if (fullq && strcmp(fullq, "0") != 0 && strcmp(fullq, "1") != 0)
		return http_fail(c, q, "bad_request", "full", "full must be 0 or 1");
	int full = fullq && strcmp(fullq, "1") == 0;
	const char *variant = format && strcmp(format, "csv") == 0 ? "csv" : full ? "full" : "json";
	/* tenancy before the cache: a hot result is still another key's (a store read only when
	 * auth is on and the key is not admin) */
	if (http_tenant_check(c, q, q->id, "job", &ret) != 0)
		return ret;
	/* a hot result: the answer built once, no store read (result_cache.c) */
	if (http_rcache_answer(c, q, variant, &ret))
		return ret;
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
		ret = http_rcache_send(c, q, variant, "text/csv; charset=utf-8", csv, strlen(csv));
		csv = NULL;
		goto out;
	}
	char *thin = NULL;
	size_t jlen = strlen(json);
	/* large series thinned unless ?full=1 (decimate.c); a result that cannot be thinned is
	 * answered whole */
	if (!full && http_result_decimate(j.id, json, jlen, &thin) == 0 && thin) {
		free(json);
		json = thin;
		jlen = strlen(json);
	}
	ret = http_rcache_send(c, q, variant, "application/json", json, jlen);
	json = NULL;
out:
	free(json);
	free(csv);
	store_job_clear(&j);
	return ret;
}

enum MHD_Result http_cancel(struct MHD_Connection *c, req *q)
{
	api_error err;
	int prev = -1, cancelled = 0;
	srv_tenant t;
	http_tenant(q, &t);
	/* a key cancels its own share: the job stops when no other owner waits on it */
	int rc = store_job_cancel_owned(q->h->st, q->id, t.filter, &prev, &cancelled);
	if (rc == STORE_ECONFLICT) {
		srv_error(&err, "conflict", NULL, "the job %s already %s and cannot be cancelled",
			  q->id, store_state_name(prev));
		return http_error(c, q, &err, NULL);
	}
	if (rc != STORE_OK) {
		srv_store_error(&err, rc, "job");
		return http_error(c, q, &err, NULL);
	}
	if (!cancelled) {
		srv_log("job", "id=%s status=%s withdrawn_by=%s", q->id, store_state_name(prev),
			q->key_id);
		return http_jsonv(c, q, 200, json_pack("{s:s, s:s, s:b, s:s}", "id", q->id, "status",
						       store_state_name(prev), "withdrawn", 1,
						       "message", "this key no longer waits on the "
						       "job; it runs on for the other keys that "
						       "asked for it"));
	}
	if (prev == JOB_RUNNING)
		srv_workers_cancel(q->h->ws, q->id);
	srv_log("job", "id=%s status=cancelled was=%s", q->id, store_state_name(prev));
	srv_waiters_notify(q->h->waiters, q->id);
	return http_answer_job(c, q, q->id, 200, 0, 0);
}

enum MHD_Result http_batch_submit(struct MHD_Connection *c, req *q)
{
	srv_http *h = q->h;
	api_error err;
	char id[40];
	int n = 0, n_new = 0, n_cached = 0;
	if (h->draining)
		return http_fail(c, q, "shutting_down", NULL,
				 "the server is shutting down and accepts no new batches");
	double t0 = srv_mono();
	srv_tenant t;
	http_tenant(q, &t);
	if (srv_batch_submit(h->st, h->cfg, &t, q->body ? q->body : "", q->len, id, &n, &n_new,
			     &n_cached, &err) != 0)
		return http_tenant_error(c, q, &t, &err);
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

/* The batch (or, with ?format=csv, its summary table) as the answer. */
static enum MHD_Result http_batch_answer(struct MHD_Connection *c, req *q, int csv)
{
	api_error err;
	char *out = NULL;
	if (srv_batch_render(q->h->st, q->id, csv, &out, &err) != 0)
		return http_error(c, q, &err, NULL);
	if (csv)
		return http_send(c, q, 200, "text/csv; charset=utf-8", out, strlen(out),
				 MHD_RESPMEM_MUST_FREE, NULL);
	return http_json(c, q, 200, out);
}

/* ?format: 0 json (or absent), 1 csv, -1 anything else. */
static int http_batch_format(struct MHD_Connection *c)
{
	const char *format = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "format");
	if (format && strcmp(format, "json") != 0 && strcmp(format, "csv") != 0)
		return -1;
	return format && strcmp(format, "csv") == 0;
}

/* GET /api/v1/batches: the caller's batches (all with auth off or for admin), newest first,
 * ?limit (1..SRV_LIST_MAX, default 50) and ?before=<batch id> for the next page; each with
 * its size, how many cases have ended and its link (the cases: GET /api/v1/batches/{id}). */
enum MHD_Result http_batch_list(struct MHD_Connection *c, req *q)
{
	api_error err;
	double limit = 50;
	store_batch *v = NULL;
	int n = 0;
	const char *before = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "before");
	if (http_query_num(c, "limit", 1, SRV_LIST_MAX, &limit) < 0 || limit != floor(limit))
		return http_fail(c, q, "bad_request", "limit", "limit must be a whole number from 1 to 500");
	if (before && before[0] == '\0')
		before = NULL;
	if (before && !http_valid_id(before, strlen(before)))
		return http_fail(c, q, "bad_request", "before", "before must be a batch id");
	srv_tenant t;
	http_tenant(q, &t);
	/* one more than asked: tells whether a next page exists */
	int rc = store_batch_list(q->h->st, t.filter, before, (int)limit + 1, &v, &n);
	if (rc != STORE_OK) {
		srv_store_error(&err, rc, "cannot list batches");
		return http_error(c, q, &err, NULL);
	}
	json_t *arr = json_array();
	int shown = n > (int)limit ? (int)limit : n;
	for (int i = 0; arr && i < shown; i++) {
		char self[96];
		snprintf(self, sizeof self, "/api/v1/batches/%s", v[i].id);
		json_t *b = json_pack("{s:s, s:o, s:i, s:i, s:f, s:{s:s}}", "id", v[i].id, "created_at",
				      http_time(v[i].created_ms), "total", v[i].n_cases, "ended", v[i].n_ended,
				      "progress", v[i].n_cases ? (double)v[i].n_ended / v[i].n_cases : 1.0,
				      "links", "self", self);
		if (b && v[i].label)
			json_object_set_new(b, "label", json_string(v[i].label));
		json_array_append_new(arr, b);
	}
	json_t *o = json_pack("{s:o, s:o}", "batches", arr ? arr : json_null(), "next",
			      n > (int)limit ? json_string(v[shown - 1].id) : json_null());
	store_batch_list_free(v, n);
	return http_jsonv(c, q, 200, o);
}

enum MHD_Result http_batch_get(struct MHD_Connection *c, req *q)
{
	enum MHD_Result ret;
	int csv = http_batch_format(c);
	if (csv < 0)
		return http_fail(c, q, "bad_request", "format", "format must be json or csv");
	if (http_tenant_check(c, q, q->id, "batch", &ret) != 0)
		return ret;
	return http_batch_answer(c, q, csv);
}

/* Cancels the batch's queued and running jobs; answers the batch as JSON (a ?format is
 * still checked, as on GET). */
enum MHD_Result http_batch_cancel(struct MHD_Connection *c, req *q)
{
	api_error err;
	int cancelled = 0;
	if (http_batch_format(c) < 0)
		return http_fail(c, q, "bad_request", "format", "format must be json or csv");
	srv_tenant t;
	http_tenant(q, &t);
	/* a key's cancel spares the cases another key also waits on */
	int rc = store_batch_cancel_owned(q->h->st, q->id, t.filter, &cancelled);
	if (rc != STORE_OK) {
		srv_store_error(&err, rc, "batch");
		if (rc == STORE_ENOTFOUND)
			snprintf(err.message, sizeof err.message, "no batch %s", q->id);
		return http_error(c, q, &err, NULL);
	}
	srv_log("batch", "id=%s status=cancelled jobs=%d", q->id, cancelled);
	return http_batch_answer(c, q, 0);
}
