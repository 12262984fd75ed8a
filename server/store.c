/* server/store.c: the store's dispatch: store_open_url picks the backend (SQLite embedded,
 * PostgreSQL shared) and every store.h call goes through the handle's table of functions. */
#include "store_backend.h"

#include <errno.h>
#include <nettle/sha2.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include "limits.h"

/* What store.c reads of any backend's handle: its table. */
struct store {
	const store_ops *ops;
};

static int store_is_pg_url(const char *url)
{
	return url && (strncmp(url, "postgresql://", 13) == 0 || strncmp(url, "postgres://", 11) == 0);
}

int store_open_url(const char *url, const char *data_dir, store **out, char *err, size_t errlen)
{
	int result = STORE_EDB;
	*out = NULL;
	if (!url || !url[0] || strcmp(url, "sqlite") == 0) {
		char path[SRV_MAX_FSPATH + 64];
		int n = snprintf(path, sizeof path, "%s/drilldyn.db", data_dir ? data_dir : ".");
		if (n < 0 || (size_t)n >= sizeof path) {
			snprintf(err, errlen, "the data directory path is too long");
			goto out;
		}
		result = store_sqlite_open(path, out, err, errlen);
	} else if (store_is_pg_url(url)) {
		result = store_pg_open(url, out, err, errlen);
	} else {
		snprintf(err, errlen,
			 "store \"%s\": expected sqlite or a postgresql:// connection URI", url);
	}
out:
	return result;
}

int store_random_id(char id[40], char prefix)
{
	unsigned char r[12];
	size_t got = 0;
	while (got < sizeof r) {
		ssize_t n = getrandom(r + got, sizeof r - got, 0);
		if (n < 0 && errno == EINTR)
			continue;
		if (n <= 0)
			return STORE_EDB;
		got += (size_t)n;
	}
	id[0] = prefix;
	for (size_t i = 0; i < sizeof r; i++)
		snprintf(id + 1 + 2 * i, 3, "%02x", r[i]);
	return STORE_OK;
}

int store_open(const char *path, store **out, char *err, size_t errlen)
{
	return store_sqlite_open(path, out, err, errlen);
}

void store_close(store *st)
{
	if (st)
		st->ops->close(st);
}

const char *store_backend_name(const store *st)
{
	return st->ops->name;
}

int store_is_shared(const store *st)
{
	return st->ops->upload_put != NULL;
}

int store_job_submit(store *st, const char *kind, const char *cache_key, const char *canonical,
		     const char *label, int queue_max, store_job *out, int *existing)
{
	return st->ops->job_submit(st, NULL, 0, kind, cache_key, canonical, label, queue_max,
				   out, existing);
}

/* "" means no key, as NULL */
static const char *store_key_or_null(const char *owner)
{
	return owner && owner[0] ? owner : NULL;
}

int store_job_submit_owned(store *st, const char *owner, double cost_s, const char *kind,
			   const char *cache_key, const char *canonical, const char *label,
			   int queue_max, store_job *out, int *existing)
{
	return st->ops->job_submit(st, store_key_or_null(owner), cost_s, kind, cache_key,
				   canonical, label, queue_max, out, existing);
}

int store_job_find_by_key(store *st, const char *cache_key, store_job *out)
{
	return st->ops->job_find_by_key(st, cache_key, out);
}

int store_job_get(store *st, const char *id, store_job *out)
{
	return st->ops->job_get(st, id, out);
}

int store_job_list(store *st, const char *kind, int state, const char *before, int limit,
		   store_job **jobs, int *n)
{
	return st->ops->job_list(st, NULL, kind, state, before, limit, jobs, n);
}

int store_job_list_owned(store *st, const char *owner, const char *kind, int state,
			 const char *before, int limit, store_job **jobs, int *n)
{
	return st->ops->job_list(st, store_key_or_null(owner), kind, state, before, limit, jobs,
				 n);
}

int store_job_claim(store *st, const char *owner, int lease_s, store_job *out)
{
	return st->ops->job_claim(st, owner, lease_s, out);
}

int store_job_claim_many(store *st, const char *owner, int lease_s, int max, store_job *out,
			 int *n)
{
	return st->ops->job_claim_many(st, owner, lease_s, max, out, n);
}

int store_job_renew(store *st, const char *id, const char *owner, int lease_s)
{
	return st->ops->job_renew(st, id, owner, lease_s);
}

int store_job_progress(store *st, const char *id, const char *owner, double progress)
{
	return st->ops->job_progress(st, id, owner, progress);
}

int store_job_finish(store *st, const char *id, const char *owner, int state,
		     const char *result_json, const char *headline_json, const char *error_code,
		     const char *error_message)
{
	return st->ops->job_finish(st, id, owner, state, result_json, headline_json, error_code,
				   error_message);
}

int store_job_finish_many(store *st, const char *owner, store_finish *f, int n)
{
	return st->ops->job_finish_many(st, owner, f, n);
}

int store_job_set_error_path(store *st, const char *job_id, const char *path)
{
	return st->ops->job_set_error_path(st, job_id, path);
}

int store_job_requeue(store *st, const char *id, const char *owner, int count_attempt)
{
	return st->ops->job_requeue(st, id, owner, count_attempt);
}

int store_job_cancel(store *st, const char *id, int *prev_state)
{
	int cancelled = 0;
	return st->ops->job_cancel(st, id, NULL, prev_state, &cancelled);
}

int store_job_cancel_owned(store *st, const char *id, const char *owner, int *prev_state,
			   int *cancelled)
{
	*cancelled = 0;
	return st->ops->job_cancel(st, id, store_key_or_null(owner), prev_state, cancelled);
}

int store_requeue_expired(store *st, int max_attempts, int *requeued, int *failed)
{
	return st->ops->requeue_expired(st, max_attempts, requeued, failed);
}

int store_requeue_orphans(store *st, const char *owner, int *requeued)
{
	return st->ops->requeue_orphans(st, owner, requeued);
}

int store_result_get(store *st, const char *id, char **json)
{
	return st->ops->result_get(st, id, json);
}

int store_counts(store *st, long long counts[JOB_NSTATES])
{
	return st->ops->counts(st, counts);
}

int store_batch_submit(store *st, const char *label, const char *columns,
		       const store_batch_case *cases, int n, long long batch_queue_max,
		       char id[40], int *n_new, int *n_cached)
{
	return st->ops->batch_submit(st, NULL, label, columns, cases, n, batch_queue_max, id,
				     n_new, n_cached);
}

int store_batch_submit_owned(store *st, const char *owner, const char *label,
			     const char *columns, const store_batch_case *cases, int n,
			     long long batch_queue_max, char id[40], int *n_new, int *n_cached)
{
	return st->ops->batch_submit(st, store_key_or_null(owner), label, columns, cases, n,
				     batch_queue_max, id, n_new, n_cached);
}

int store_batch_get(store *st, const char *id, store_batch *b, store_batch_item **items, int *n)
{
	return st->ops->batch_get(st, id, b, items, n);
}

int store_batch_list(store *st, const char *owner, const char *before, int limit,
		     store_batch **out, int *n)
{
	return st->ops->batch_list(st, store_key_or_null(owner), before, limit, out, n);
}

void store_batch_list_free(store_batch *v, int n)
{
	for (int i = 0; v && i < n; i++)
		store_batch_free(&v[i], NULL, 0);
	free(v);
}

int store_batch_cancel(store *st, const char *id, int *cancelled)
{
	return st->ops->batch_cancel(st, id, NULL, cancelled);
}

int store_batch_cancel_owned(store *st, const char *id, const char *owner, int *cancelled)
{
	return st->ops->batch_cancel(st, id, store_key_or_null(owner), cancelled);
}

int store_owner_add(store *st, const char *obj_id, const char *key_id)
{
	return st->ops->owner_add(st, obj_id, key_id);
}

int store_owner_check(store *st, const char *obj_id, const char *key_id)
{
	return st->ops->owner_check(st, obj_id, key_id);
}

int store_key_usage(store *st, const char *key_id, double *cost_s, long long *batch_cases)
{
	*cost_s = 0;
	*batch_cases = 0;
	return st->ops->key_usage(st, key_id, cost_s, batch_cases);
}

int store_key_set_budget(store *st, const char *key_id, long long cost_budget_s,
			 long long batch_cases_max)
{
	return st->ops->key_set_budget(st, key_id, cost_budget_s, batch_cases_max);
}

int store_prune(store *st, const store_prune_opts *o, store_prune_report *r)
{
	memset(r, 0, sizeof *r);
	return st->ops->prune(st, o, r);
}

int store_live_bytes(store *st, long long *bytes)
{
	*bytes = 0;
	return st->ops->live_bytes(st, bytes);
}

int store_upload_referenced(store *st, const char *id)
{
	return st->ops->upload_referenced(st, id);
}

int store_key_create(store *st, const char *id, const char *hash, const char *role,
		     const char *label, int rate_per_min, int max_active)
{
	return st->ops->key_create(st, id, hash, role, label, rate_per_min, max_active);
}

int store_key_revoke(store *st, const char *id)
{
	return st->ops->key_revoke(st, id);
}

int store_key_lookup(store *st, const char *hash, store_key *out)
{
	return st->ops->key_lookup(st, hash, out);
}

int store_key_list(store *st, void (*each)(void *ctx, const store_key *k, const char *label,
					   long long created_ms), void *ctx)
{
	return st->ops->key_list(st, each, ctx);
}

int store_count_active_by(store *st, const char *key_id, long long *n)
{
	return st->ops->count_active_by(st, key_id, n);
}

int store_job_set_submitter(store *st, const char *job_id, const char *key_id)
{
	return st->ops->job_set_submitter(st, job_id, key_id);
}

int store_backup(store *st, const char *path, char *err, size_t errlen)
{
	return st->ops->backup(st, path, err, errlen);
}

int store_integrity(store *st, char *msg, size_t cap)
{
	return st->ops->integrity(st, msg, cap);
}

int store_size(store *st, long long *bytes)
{
	*bytes = 0;
	return st->ops->size(st, bytes);
}

int store_rate_take(store *st, const char *key_id, int per_min, int *wait_s)
{
	*wait_s = 0;
	return st->ops->rate_take ? st->ops->rate_take(st, key_id, per_min, wait_s)
				  : STORE_ENOTFOUND;
}

int store_listen(store *st, void (*on_event)(void *ctx, int event, const char *job_id),
		 void *ctx)
{
	return st->ops->set_listener ? st->ops->set_listener(st, on_event, ctx) : STORE_OK;
}

/* ---- Uploads -------------------------------------------------------------------------- */

/* dir/name into buf; -1 when it does not fit. */
static int store_path(char *buf, size_t cap, const char *dir, const char *name)
{
	int n = snprintf(buf, cap, "%s/%s", dir, name);
	return n < 0 || (size_t)n >= cap ? -1 : 0;
}

int store_upload_put(store *st, const char *id, const char *path)
{
	int result = STORE_EDB;
	FILE *f = NULL;
	struct stat sb;
	if (!st->ops->upload_put) {
		result = STORE_OK; /* embedded: the file in --data is the upload */
		goto out;
	}
	if (st->ops->upload_exists(st, id) == STORE_OK) {
		result = STORE_OK;
		goto out;
	}
	if (!(f = fopen(path, "rbe")) || fstat(fileno(f), &sb) != 0)
		goto out;
	result = st->ops->upload_put(st, id, f, (unsigned long long)sb.st_size);
out:
	if (f)
		fclose(f);
	return result;
}

/* Hex SHA-256 of the file f from its start. -1 on a read error. */
static int store_file_sha256(FILE *f, char hex[65])
{
	struct sha256_ctx c;
	uint8_t d[SHA256_DIGEST_SIZE];
	unsigned char buf[1 << 16];
	size_t n;
	sha256_init(&c);
	rewind(f);
	while ((n = fread(buf, 1, sizeof buf, f)) > 0)
		sha256_update(&c, n, buf);
	if (ferror(f))
		return -1;
	sha256_digest(&c, sizeof d, d);
	for (size_t i = 0; i < sizeof d; i++)
		snprintf(hex + 2 * i, 3, "%02x", d[i]);
	return 0;
}

int store_upload_fetch(store *st, const char *id, const char *dir)
{
	int result = STORE_EDB;
	char final[SRV_MAX_FSPATH + 96], tmp[SRV_MAX_FSPATH + 128], name[48], hex[65];
	unsigned char r[8];
	unsigned long long size = 0;
	FILE *f = NULL;
	tmp[0] = '\0';
	if (store_path(final, sizeof final, dir, id) != 0)
		goto out;
	if (access(final, R_OK) == 0) {
		result = STORE_OK;
		goto out;
	}
	if (!st->ops->upload_get) {
		result = STORE_ENOTFOUND;
		goto out;
	}
	if (getrandom(r, sizeof r, 0) != (ssize_t)sizeof r)
		goto out;
	/* the tmp-*.part name main.c sweeps away after a crash */
	snprintf(name, sizeof name, "tmp-%02x%02x%02x%02x%02x%02x%02x%02x.part", r[0], r[1], r[2],
		 r[3], r[4], r[5], r[6], r[7]);
	if (store_path(tmp, sizeof tmp, dir, name) != 0 || !(f = fopen(tmp, "w+xe"))) {
		tmp[0] = '\0';
		goto out;
	}
	if ((result = st->ops->upload_get(st, id, f, &size)) != STORE_OK)
		goto out;
	result = STORE_EDB;
	if (fflush(f) != 0 || fsync(fileno(f)) != 0) {
		result = errno == ENOSPC || errno == EDQUOT ? STORE_ENOSPACE : STORE_EDB;
		goto out;
	}
	/* content-addressed: a copy whose bytes do not hash to its id is never used */
	if (store_file_sha256(f, hex) != 0 || strcmp(hex, id) != 0)
		goto out;
	if (rename(tmp, final) != 0)
		goto out;
	tmp[0] = '\0';
	result = STORE_OK;
out:
	if (f)
		fclose(f);
	if (tmp[0])
		unlink(tmp);
	return result;
}
