/* server/tenancy.c: the owner rules and per-key budgets (issue 19) for the request handlers
 * and batches: an upload is usable only by a key that owns it, and a key's queued estimated
 * cost and batch cases stay within its budgets, counted in the store (so on every node). */
#include "srv.h"

#include <jansson.h>
#include <string.h>

#include "upload.h"

int srv_budget_check(store *st, srv_tenant *t, double cost_s, long long cases, api_error *err)
{
	int result = 0;
	double used = 0;
	long long used_cases = 0;
	t->over = NULL;
	if (!t->key_id || (t->cost_budget <= 0 && (t->cases_max <= 0 || cases == 0)))
		goto out;
	int rc = store_key_usage(st, t->key_id, &used, &used_cases);
	if (rc != STORE_OK) {
		srv_store_error(err, rc, "cannot check the key's budget");
		result = -1;
		goto out;
	}
	/* a request larger than the whole budget is refused too: it could never fit */
	if (t->cost_budget > 0 && used + cost_s > (double)t->cost_budget) {
		t->over = "key_cost_budget";
		t->limit = (double)t->cost_budget;
		t->used = used;
		t->asked = cost_s;
		srv_error(err, "budget_exceeded", NULL,
			  "the key %s has %.0f s of estimated run time queued or running; %.0f s more "
			  "would pass its key_cost_budget of %lld s: wait for some to finish, or ask "
			  "for less", t->key_id, used, cost_s, t->cost_budget);
		result = -1;
	} else if (t->cases_max > 0 && cases > 0 && used_cases + cases > t->cases_max) {
		t->over = "key_batch_cases_max";
		t->limit = (double)t->cases_max;
		t->used = (double)used_cases;
		t->asked = (double)cases;
		srv_error(err, "budget_exceeded", NULL,
			  "the key %s has %lld batch cases queued or running; %lld more would pass its "
			  "key_batch_cases_max of %lld: wait for some to finish, or send fewer",
			  t->key_id, used_cases, cases, t->cases_max);
		result = -1;
	}
out:
	return result;
}

int srv_tenant_upload(store *st, const srv_tenant *t, const char *canonical, api_error *err)
{
	int result = 0;
	json_t *root = NULL;
	if (!t || !t->filter || !canonical || !strstr(canonical, "\"upload\""))
		goto out;
	if (!(root = json_loads(canonical, 0, NULL)))
		goto out; /* not JSON: validation reports it */
	const char *id = json_string_value(json_object_get(json_object_get(root, "params"),
							   "upload"));
	if (id && store_owner_check(st, id, t->filter) != STORE_OK) {
		/* the same answer as for an upload that does not exist */
		api_upload_missing(err, id);
		result = -1;
	}
out:
	json_decref(root);
	return result;
}
