/* server/store_backend.h: what a store backend gives store.c (the dispatch): one table of
 * functions with store.h's signatures. Included only by store.c and the store_*.c backends.
 *
 * Every backend's handle (its own struct store) begins with `const store_ops *ops`, which
 * is all store.c reads of it. A call a backend does not have is NULL in its table: store.c
 * then gives the embedded behaviour (see each entry). */
#ifndef SRV_STORE_BACKEND_H
#define SRV_STORE_BACKEND_H

/* The SQLite backend compiles its public entry points under store_sqlite_* names (store.c
 * defines the store_* ones and dispatches); it defines STORE_BACKEND_SQLITE first. */
#ifdef STORE_BACKEND_SQLITE
#define store_open store_sqlite_open
#define store_close store_sqlite_close
#define store_job_submit store_sqlite_job_submit
#define store_job_find_by_key store_sqlite_job_find_by_key
#define store_job_get store_sqlite_job_get
#define store_job_list store_sqlite_job_list
#define store_job_claim store_sqlite_job_claim
#define store_job_claim_many store_sqlite_job_claim_many
#define store_job_renew store_sqlite_job_renew
#define store_job_progress store_sqlite_job_progress
#define store_job_finish store_sqlite_job_finish
#define store_job_finish_many store_sqlite_job_finish_many
#define store_job_set_error_path store_sqlite_job_set_error_path
#define store_job_requeue store_sqlite_job_requeue
#define store_job_cancel store_sqlite_job_cancel
#define store_requeue_expired store_sqlite_requeue_expired
#define store_requeue_orphans store_sqlite_requeue_orphans
#define store_result_get store_sqlite_result_get
#define store_counts store_sqlite_counts
#define store_batch_submit store_sqlite_batch_submit
#define store_batch_get store_sqlite_batch_get
#define store_batch_cancel store_sqlite_batch_cancel
#define store_batch_list store_sqlite_batch_list
#define store_key_create store_sqlite_key_create
#define store_key_revoke store_sqlite_key_revoke
#define store_key_lookup store_sqlite_key_lookup
#define store_key_list store_sqlite_key_list
#define store_count_active_by store_sqlite_count_active_by
#define store_job_set_submitter store_sqlite_job_set_submitter
#define store_job_submit_owned store_sqlite_job_submit_owned
#define store_batch_submit_owned store_sqlite_batch_submit_owned
#define store_job_list_owned store_sqlite_job_list_owned
#define store_job_cancel_owned store_sqlite_job_cancel_owned
#define store_batch_cancel_owned store_sqlite_batch_cancel_owned
#define store_owner_add store_sqlite_owner_add
#define store_owner_check store_sqlite_owner_check
#define store_key_usage store_sqlite_key_usage
#define store_key_set_budget store_sqlite_key_set_budget
#define store_prune store_sqlite_prune
#define store_live_bytes store_sqlite_live_bytes
#define store_upload_referenced store_sqlite_upload_referenced
#define store_backup store_sqlite_backup
#define store_integrity store_sqlite_integrity
#define store_size store_sqlite_size
#endif

#include "store.h"

#include <stdio.h>

/* The largest group of oldest jobs a size-capped prune takes at once: groups double from 1
 * (so at most twice the jobs needed go), and each group costs one pass over batch_jobs. */
#define STORE_PRUNE_GROUP_MAX 4096

typedef struct store_ops {
	const char *name; /* "sqlite", "postgresql" */
	void (*close)(store *st);
	/* the owned forms: store_job_submit & co. call them with owner NULL */
	int (*job_submit)(store *st, const char *owner, double cost_s, const char *kind,
			  const char *cache_key, const char *canonical, const char *label,
			  int queue_max, store_job *out, int *existing);
	int (*job_find_by_key)(store *st, const char *cache_key, store_job *out);
	int (*job_get)(store *st, const char *id, store_job *out);
	int (*job_list)(store *st, const char *owner, const char *kind, int state,
			const char *before, int limit, store_job **jobs, int *n);
	int (*job_claim)(store *st, const char *owner, int lease_s, store_job *out);
	int (*job_claim_many)(store *st, const char *owner, int lease_s, int max, store_job *out,
			      int *n);
	int (*job_renew)(store *st, const char *id, const char *owner, int lease_s);
	int (*job_progress)(store *st, const char *id, const char *owner, double progress);
	int (*job_finish)(store *st, const char *id, const char *owner, int state,
			  const char *result_json, const char *headline_json,
			  const char *error_code, const char *error_message);
	int (*job_finish_many)(store *st, const char *owner, store_finish *f, int n);
	int (*job_set_error_path)(store *st, const char *job_id, const char *path);
	int (*job_requeue)(store *st, const char *id, const char *owner, int count_attempt);
	int (*job_cancel)(store *st, const char *id, const char *owner, int *prev_state,
			  int *cancelled);
	int (*requeue_expired)(store *st, int max_attempts, int *requeued, int *failed);
	int (*requeue_orphans)(store *st, const char *owner, int *requeued);
	int (*result_get)(store *st, const char *id, char **json);
	int (*counts)(store *st, long long counts[JOB_NSTATES]);
	int (*batch_submit)(store *st, const char *owner, const char *label, const char *columns,
			    const store_batch_case *cases, int n, long long batch_queue_max,
			    char id[40], int *n_new, int *n_cached);
	int (*batch_get)(store *st, const char *id, store_batch *b, store_batch_item **items,
			 int *n);
	int (*batch_cancel)(store *st, const char *id, const char *owner, int *cancelled);
	int (*batch_list)(store *st, const char *owner, const char *before, int limit,
			  store_batch **out, int *n);
	int (*key_create)(store *st, const char *id, const char *hash, const char *role,
			  const char *label, int rate_per_min, int max_active);
	int (*key_revoke)(store *st, const char *id);
	int (*key_lookup)(store *st, const char *hash, store_key *out);
	int (*key_list)(store *st,
			void (*each)(void *ctx, const store_key *k, const char *label,
				     long long created_ms),
			void *ctx);
	int (*count_active_by)(store *st, const char *key_id, long long *n);
	int (*job_set_submitter)(store *st, const char *job_id, const char *key_id);
	int (*owner_add)(store *st, const char *obj_id, const char *key_id);
	int (*owner_check)(store *st, const char *obj_id, const char *key_id);
	int (*key_usage)(store *st, const char *key_id, double *cost_s, long long *batch_cases);
	int (*key_set_budget)(store *st, const char *key_id, long long cost_budget_s,
			      long long batch_cases_max);
	int (*prune)(store *st, const store_prune_opts *o, store_prune_report *r);
	int (*live_bytes)(store *st, long long *bytes);
	int (*upload_referenced)(store *st, const char *id);
	int (*backup)(store *st, const char *path, char *err, size_t errlen);
	int (*integrity)(store *st, char *msg, size_t cap);
	int (*size)(store *st, long long *bytes);
	/* Shared-store calls; NULL in the embedded backend (uploads are files in --data,
	 * rates are counted per process, a finished job is announced in-process only). */
	int (*upload_put)(store *st, const char *id, FILE *f, unsigned long long size);
	int (*upload_get)(store *st, const char *id, FILE *f, unsigned long long *size);
	int (*upload_exists)(store *st, const char *id);
	int (*rate_take)(store *st, const char *key_id, int per_min, int *wait_s);
	int (*set_listener)(store *st, void (*on_event)(void *ctx, int event, const char *job_id),
			    void *ctx);
} store_ops;

/* A random id: prefix + 24 hex digits (96 bits; unguessable, so listing is the only way to
 * learn other people's jobs). STORE_OK or STORE_EDB. */
int store_random_id(char id[40], char prefix);

/* The backends' tables and openers. */
extern const store_ops store_sqlite_ops;
int store_sqlite_open(const char *path, store **out, char *err, size_t errlen);
int store_pg_open(const char *conninfo, store **out, char *err, size_t errlen);
/* 1 when this build has the PostgreSQL backend (libpq), 0 otherwise. */
int store_pg_available(void);

#endif
