/* server/access.c: who may do what: API keys (Bearer or X-API-Key, stored as hashes), the
 * role each route needs (routes.c), per-key token-bucket rates, CORS, and the keys routes. */
#include "http_int.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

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

int http_authorize(struct MHD_Connection *c, req *q, enum MHD_Result *ret)
{
	srv_http *h = q->h;
	api_error err;
	int need = q->route->role;
	if (!h->auth_on || need == 0)
		return 0;
	int blocked = http_guard_auth_blocked(h, q->client);
	if (blocked) {
		atomic_fetch_add(&h->rate_limited, 1);
		q->retry_after = blocked;
		srv_error(&err, "auth_throttled", NULL,
			  "more than %d requests from this address had a missing or wrong API key "
			  "in %d s; retry in %d s", SRV_AUTH_FAIL_MAX, SRV_AUTH_FAIL_WINDOW_S, blocked);
		*ret = http_error(c, q, &err, NULL);
		return -1;
	}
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
		http_guard_auth_failed(h, q->client);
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
		if (rc == STORE_OK || rc == STORE_ENOTFOUND)
			http_guard_auth_failed(h, q->client);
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
	q->key_admin = srv_role_rank(k.role) >= 3;
	q->key_cost_budget = k.cost_budget ? k.cost_budget : h->cfg->key_cost_budget;
	q->key_batch_cases_max = k.batch_cases_max ? k.batch_cases_max : h->cfg->key_batch_cases_max;
	/* a shared store counts the key's rate for every node */
	int wait = 0;
	int rrc = store_rate_take(h->st, k.id, q->key_rate, &wait);
	if (rrc == STORE_ENOTFOUND)
		wait = http_rate_take(h, k.id, q->key_rate);
	else if (rrc != STORE_OK) {
		srv_store_error(&err, rrc, "cannot check the key's rate");
		*ret = http_error(c, q, &err, NULL);
		return -1;
	}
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

/* ---- Tenancy (issue 19): a key sees and uses only what it owns; admin sees all ---------- */

void http_tenant(const req *q, srv_tenant *t)
{
	memset(t, 0, sizeof *t);
	if (!q->key_id[0])
		return; /* auth off: no owners, no budgets, everything visible */
	t->key_id = q->key_id;
	t->filter = q->key_admin ? NULL : q->key_id;
	t->cost_budget = q->key_cost_budget;
	t->cases_max = q->key_batch_cases_max;
}

int http_tenant_check(struct MHD_Connection *c, req *q, const char *obj_id, const char *what,
		      enum MHD_Result *ret)
{
	api_error err;
	srv_tenant t;
	http_tenant(q, &t);
	if (!t.filter)
		return 0;
	int rc = store_owner_check(q->h->st, obj_id, t.filter);
	if (rc == STORE_OK)
		return 0;
	/* the very answer of a missing job or batch: another key's ids do not leak */
	srv_store_error(&err, rc, what);
	if (rc == STORE_ENOTFOUND && strcmp(what, "batch") == 0)
		snprintf(err.message, sizeof err.message, "no batch %s", obj_id);
	*ret = http_error(c, q, &err, NULL);
	return -1;
}

enum MHD_Result http_tenant_error(struct MHD_Connection *c, req *q, const srv_tenant *t,
				  const api_error *err)
{
	if (!t->over || strcmp(err->code, "budget_exceeded") != 0)
		return http_error(c, q, err, NULL);
	json_error_t je;
	api_error e = *err;
	char *s = api_error_json(&e);
	json_t *o = s ? json_loads(s, 0, &je) : NULL;
	json_t *eo = json_object_get(o, "error");
	free(s);
	if (!eo) {
		json_decref(o);
		return http_error(c, q, err, NULL);
	}
	json_object_set_new(eo, "budget", json_string(t->over));
	json_object_set_new(eo, "limit", json_real(t->limit));
	json_object_set_new(eo, "used", json_real(t->used));
	json_object_set_new(eo, "asked", json_real(t->asked));
	q->retry_after = HTTP_RETRY_AFTER_S;
	atomic_fetch_add(&q->h->rate_limited, 1);
	return http_jsonv(c, q, 429, o);
}

/* Then answers carry the CORS headers. */
void http_cors(struct MHD_Connection *c, req *q)
{
	const char *o = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Origin");
	const srv_config *cfg = q->h->cfg;
	for (int i = 0; o && i < cfg->ncors; i++)
		if (strcmp(o, cfg->cors_origins[i]) == 0) {
			snprintf(q->origin, sizeof q->origin, "%s", o);
			return;
		}
}

enum MHD_Result http_preflight(struct MHD_Connection *c, req *q, const char *allow)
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
/* ---- Keys (admin): list, create (the key is in this answer only), revoke ------------------ */

static void http_key_json(void *ctx, const store_key *k, const char *label, long long created)
{
	json_t *arr = ctx;
	json_t *o = json_pack("{s:s, s:s, s:o, s:i, s:i, s:o}", "id", k->id, "role", k->role,
			      "created_at", http_time(created), "rate_per_min", k->rate_per_min,
			      "max_active", k->max_active, "revoked_at", http_time(k->revoked_ms));
	if (o) {
		json_object_set_new(o, "cost_budget", json_integer((json_int_t)k->cost_budget));
		json_object_set_new(o, "batch_cases_max", json_integer((json_int_t)k->batch_cases_max));
	}
	if (o && label)
		json_object_set_new(o, "label", json_string(label));
	if (o)
		json_array_append_new(arr, o);
}

enum MHD_Result http_key_revoke(struct MHD_Connection *c, req *q)
{
	api_error err;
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

/* A whole number field of a key in [0, hi]: 0 with *out set (0 when absent), or -1 with
 * err naming the field (never truncated). */
static int http_key_limit_ll(json_t *v, const char *name, json_int_t hi, long long *out,
			     api_error *err)
{
	*out = 0;
	if (!v)
		return 0;
	if (!json_is_integer(v) || json_integer_value(v) < 0 || json_integer_value(v) > hi) {
		srv_error(err, "invalid_value", name, "%s must be a whole number from 0 to %lld (0: "
			  "the server's default)", name, (long long)hi);
		return -1;
	}
	*out = (long long)json_integer_value(v);
	return 0;
}

/* http_key_limit_ll into an int (hi fits one). */
static int http_key_limit(json_t *v, const char *name, json_int_t hi, int *out, api_error *err)
{
	long long x = 0;
	int r = http_key_limit_ll(v, name, hi, &x, err);
	*out = (int)x;
	return r;
}

enum MHD_Result http_key_create(struct MHD_Connection *c, req *q)
{
	json_error_t je;
	api_error err;
	const char *role = NULL, *label = NULL;
	json_t *jrate = NULL, *jactive = NULL, *jcost = NULL, *jcases = NULL;
	int rate = 0, max_active = 0;
	long long cost_budget = 0, cases_max = 0;
	json_t *b = json_loadb(q->body ? q->body : "", q->len, JSON_REJECT_DUPLICATES, &je);
	if (!b || json_unpack_ex(b, &je, JSON_STRICT, "{s:s, s?s, s?o, s?o, s?o, s?o}", "role", &role,
				 "label", &label, "rate_per_min", &jrate, "max_active", &jactive,
				 "cost_budget", &jcost, "batch_cases_max", &jcases) != 0 ||
	    !srv_role_rank(role) || (label && strlen(label) > SRV_MAX_LABEL_CHARS)) {
		json_decref(b);
		return http_fail(c, q, b ? "invalid_value" : "invalid_json", NULL,
				 "a key is {\"role\": \"read\"|\"submit\"|\"admin\", \"label\"?, "
				 "\"rate_per_min\"?, \"max_active\"?, \"cost_budget\"?, "
				 "\"batch_cases_max\"?}");
	}
	if (http_key_limit(jrate, "rate_per_min", SRV_MAX_KEY_RATE, &rate, &err) != 0 ||
	    http_key_limit(jactive, "max_active", SRV_MAX_KEY_ACTIVE, &max_active, &err) != 0 ||
	    http_key_limit_ll(jcost, "cost_budget", SRV_MAX_KEY_COST_BUDGET, &cost_budget, &err) != 0 ||
	    http_key_limit_ll(jcases, "batch_cases_max", SRV_MAX_KEY_BATCH_CASES, &cases_max, &err) !=
		    0) {
		json_decref(b);
		return http_error(c, q, &err, NULL);
	}
	char key[128], id[24];
	int rc = srv_key_new(q->h->st, role, label, rate, max_active, key, id);
	if (rc == 0 && (cost_budget || cases_max) &&
	    store_key_set_budget(q->h->st, id, cost_budget, cases_max) != STORE_OK)
		rc = -1;
	json_t *o = rc == 0 ? json_pack("{s:s, s:s, s:s}", "id", id, "role", role, "key", key) : NULL;
	if (o)
		srv_log("key", "id=%s role=%s status=created by=%s", id, role,
			q->key_id[0] ? q->key_id : "-");
	json_decref(b); /* role and label were borrowed from it */
	if (!o)
		return http_fail(c, q, "internal", NULL, "cannot create the key");
	return http_jsonv(c, q, 201, o);
}

enum MHD_Result http_keys_list(struct MHD_Connection *c, req *q)
{
	json_t *arr = json_array();
	if (!arr || store_key_list(q->h->st, http_key_json, arr) != STORE_OK) {
		json_decref(arr);
		return http_fail(c, q, "database_error", NULL, "cannot list keys");
	}
	return http_jsonv(c, q, 200, json_pack("{s:o}", "keys", arr));
}
