/* server/store.h: the job store interface (DESIGN 4): jobs, their leases and their results.
 * SQLite (store_sqlite.c) is the embedded backend; a PostgreSQL one can mirror every call.
 *
 * All job-claiming logic lives behind this interface: a claim is one atomic statement that
 * takes the oldest queued job and gives it a lease (owner id + expiry). Leases that expire
 * are re-queued by store_requeue_expired(), so a worker that vanishes loses no job.
 *
 * Thread safety: one store handle may be used from any number of threads at once (calls
 * are serialised inside). A forked child must never use its parent's handle.
 * Times are wall-clock milliseconds since the Unix epoch (0 means "not yet"). */
#ifndef SRV_STORE_H
#define SRV_STORE_H

#include <stddef.h>

typedef struct store store;

/* One status enum for the store; STORE_OK is 0. */
typedef enum {
	STORE_OK = 0,
	STORE_ENOTFOUND, /* no such job (or, for a claim, no queued job) */
	STORE_ECONFLICT, /* the job is not in a state that allows this, or the lease is lost */
	STORE_EFULL,     /* the queue holds its maximum of queued jobs */
	STORE_EDB,       /* the database failed (I/O, corruption, busy past the timeout) */
	STORE_ENOMEM,
	STORE_ENOSPACE,  /* the disk is full: nothing was written */
	STORE_EUNAVAILABLE, /* a shared store's database cannot be reached now (retry later) */
	STORE_NSTATUS
} store_status;

/* A sentence for a status; static storage, never NULL. */
const char *store_strerror(int status);

typedef enum {
	JOB_QUEUED,
	JOB_RUNNING,
	JOB_SUCCEEDED,
	JOB_FAILED,
	JOB_CANCELLED,
	JOB_NSTATES
} job_state;

/* "queued", "running", ...; "unknown" out of range. Static storage. */
const char *store_state_name(int state);
/* The state named s, or -1. */
int store_state_parse(const char *s);
/* 1 when a job in this state will not change any more. */
int store_state_final(int state);

/* A job row. Strings in the fixed arrays are NUL-terminated; the pointers are new
 * allocations owned by the struct (store_job_clear frees them), NULL when absent. */
typedef struct {
	char id[40];
	char kind[48];
	char cache_key[65];
	char *canonical; /* the canonical request; NULL in listings */
	char *label;
	int state; /* job_state */
	double progress;
	int attempts; /* how many times a worker claimed it */
	long long created_ms, started_ms, finished_ms;
	char error_code[48];  /* "" unless failed or cancelled */
	char *error_message;  /* NULL unless failed or cancelled */
	char error_path[256]; /* the request field the error names, "" when none */
} store_job;

void store_job_clear(store_job *j);

/* Opens (creating and migrating as needed) the database at path: WAL journal, FULL
 * synchronous for job state, a busy timeout, schema versioned by PRAGMA user_version.
 * On failure returns a status and writes a sentence to err. *out: new handle. */
int store_open(const char *path, store **out, char *err, size_t errlen);
/* Finalises every statement and closes the database. NULL is allowed. */
void store_close(store *st);

/* Submits a job: when a queued, running or succeeded job with the same cache key exists,
 * fills *out with it and sets *existing = 1; otherwise inserts a new queued job (committed
 * with full durability before returning), fills *out and sets *existing = 0.
 * STORE_EFULL when queue_max jobs are already queued. label may be NULL. */
int store_job_submit(store *st, const char *kind, const char *cache_key, const char *canonical,
		     const char *label, int queue_max, store_job *out, int *existing);
/* The newest queued, running or succeeded job with this cache key, or STORE_ENOTFOUND. */
int store_job_find_by_key(store *st, const char *cache_key, store_job *out);
/* The job with this id, or STORE_ENOTFOUND. */
int store_job_get(store *st, const char *id, store_job *out);
/* Newest first: at most limit jobs, filtered by kind (NULL: any) and state (-1: any),
 * older than the job before (NULL: from the newest; STORE_ENOTFOUND when no such job).
 * *jobs: new array of *n jobs; free with store_job_list_free. */
int store_job_list(store *st, const char *kind, int state, const char *before, int limit,
		   store_job **jobs, int *n);
void store_job_list_free(store_job *jobs, int n);

/* Claims a queued job atomically: it becomes running with a lease held by owner for
 * lease_s seconds, and its attempt counter goes up. STORE_ENOTFOUND when none. Fair order:
 * interactive jobs (oldest first) and batch jobs take turns, and batches take turns among
 * themselves (round-robin, each batch's cases oldest first). */
int store_job_claim(store *st, const char *owner, int lease_s, store_job *out);
/* Claims up to max queued jobs (1 <= max) in one transaction: each one exactly as
 * store_job_claim would claim it (running, lease held by owner for lease_s seconds, attempt
 * counter up), picked in the same fair order as max successive store_job_claim calls
 * (interactive and batch jobs take turns, batches round-robin), so a group never lets a
 * batch jump ahead of a queued interactive job. out: caller's array of max jobs, the first
 * *n filled (free each with store_job_clear). STORE_ENOTFOUND with *n = 0 when none was
 * queued; on any other error nothing is claimed and *n = 0.
 * Durability: a claim need not survive a power loss (the job is then simply still queued,
 * or running with a lease that recovery re-queues), so a backend may commit it without
 * waiting for the disk; it must still be atomic, and visible to every node at once (the
 * PostgreSQL backend: SELECT ... ORDER BY ... LIMIT max FOR UPDATE SKIP LOCKED). */
int store_job_claim_many(store *st, const char *owner, int lease_s, int max, store_job *out,
			 int *n);
/* Extends the lease of a running job held by owner. STORE_ECONFLICT when the lease was
 * lost (the job was cancelled or re-queued). */
int store_job_renew(store *st, const char *id, const char *owner, int lease_s);
/* Progress of a running job held by owner (cheap: not fully durable). */
int store_job_progress(store *st, const char *id, const char *owner, double progress);
/* Ends a running job held by owner: JOB_SUCCEEDED with result_json and its headline_json
 * (the summary numbers of a batch table; may be NULL) stored in the result table in the
 * same transaction, or JOB_FAILED with error_code and error_message.
 * STORE_ECONFLICT when the lease was lost. */
int store_job_finish(store *st, const char *id, const char *owner, int state,
		     const char *result_json, const char *headline_json, const char *error_code,
		     const char *error_message);
/* One finished job for store_job_finish_many (borrowed strings): state JOB_SUCCEEDED with
 * result_json (NULL stores "{}") and headline_json (may be NULL), or JOB_FAILED with
 * error_code and error_message. status is written by the call. */
typedef struct {
	const char *id;
	int state;
	const char *result_json, *headline_json, *error_code, *error_message;
	int status; /* out: STORE_OK, or STORE_ECONFLICT when owner had lost that job's lease */
} store_finish;
/* Group commit: ends n running jobs held by owner in ONE transaction, each as
 * store_job_finish would (state, result row, error), committed with full durability (one
 * fsync for the group) before the call returns, so a caller may tell clients of any of them
 * once it returns STORE_OK. A job whose lease was lost (cancelled, re-queued) is left as it
 * is and gets f[i].status = STORE_ECONFLICT; it does not fail the others. Returns STORE_OK
 * when the transaction committed; any other status means nothing at all was written and
 * every f[i].status is that status (the caller may retry, or leave the leases to expire).
 * n = 0 is a no-op returning STORE_OK. */
int store_job_finish_many(store *st, const char *owner, store_finish *f, int n);
/* Records the request field (api_error.path) that a job's coming failure names; called
 * before store_job_finish(JOB_FAILED). NULL or "" stores none. */
int store_job_set_error_path(store *st, const char *job_id, const char *path);
/* Returns a running job held by owner to the queue. count_attempt = 0 takes back the
 * claim's attempt (the server stopped, not the job's fault). */
int store_job_requeue(store *st, const char *id, const char *owner, int count_attempt);
/* Cancels a queued or running job; *prev_state receives its state before. STORE_ECONFLICT
 * when it had already ended. */
int store_job_cancel(store *st, const char *id, int *prev_state);
/* Jobs whose lease expired: back to the queue, or failed when they already had
 * max_attempts attempts. Counts go to *requeued and *failed (either may be NULL). */
int store_requeue_expired(store *st, int max_attempts, int *requeued, int *failed);
/* At start-up, with the data directory locked: running jobs not leased by owner belong to
 * a server that is gone; back to the queue without counting the attempt. */
int store_requeue_orphans(store *st, const char *owner, int *requeued);
/* The result of a succeeded job: *json new string (caller frees). STORE_ENOTFOUND. */
int store_result_get(store *st, const char *id, char **json);
/* Number of jobs in each state. */
int store_counts(store *st, long long counts[JOB_NSTATES]);

/* ---- Batches (DESIGN 5.3, 5.6) ---------------------------------------------------------- */

/* One validated case of a batch (borrowed strings). inputs: the case's varying inputs as
 * JSON text (a sweep row), or NULL. */
typedef struct {
	const char *kind, *cache_key, *canonical, *label, *inputs;
	double cost_s; /* the case's estimated run time (the per-key budget), 0 when unknown */
} store_batch_case;

/* Inserts a batch and its n cases in one transaction (fully durable before it returns):
 * a case whose cache key names a queued, running or succeeded job is linked to that job
 * (cached, not recomputed; identical cases inside the batch share one job); the others
 * become queued jobs of this batch. STORE_EFULL when the queued batch jobs would pass
 * batch_queue_max (nothing is inserted). columns: JSON text of the sweep's column paths,
 * or NULL. id receives the batch id ("b" + 24 hex digits); *n_new and *n_cached the
 * counts. */
int store_batch_submit(store *st, const char *label, const char *columns,
		       const store_batch_case *cases, int n, long long batch_queue_max,
		       char id[40], int *n_new, int *n_cached);

typedef struct {
	char id[40];
	char *label;   /* NULL when none */
	char *columns; /* JSON text, NULL for a jobs-array batch */
	long long created_ms;
	int n_cases;
	long long seq;
	int n_ended; /* cases whose job has ended (store_batch_list only; 0 elsewhere) */
} store_batch;

typedef struct {
	int index;
	char job_id[40];
	char kind[48];
	int cached;
	int state;
	double progress;
	char error_code[48];
	char *inputs;   /* JSON text or NULL */
	char *label;    /* the job's label or NULL */
	char *headline; /* JSON text of a succeeded job's headline, or NULL */
	char *error_message;
} store_batch_item;

/* The batch with this id and its cases in order (*items: new array of *n; free with
 * store_batch_free). STORE_ENOTFOUND. */
int store_batch_get(store *st, const char *id, store_batch *b, store_batch_item **items,
		    int *n);
void store_batch_free(store_batch *b, store_batch_item *items, int n);
/* The batches newest first, at most limit of them, those before the batch `before` (its
 * id; NULL: from the newest), owned by owner (NULL: all): *out a new array of *n, each
 * with n_ended set (free with store_batch_list_free). An unknown `before` gives none. */
int store_batch_list(store *st, const char *owner, const char *before, int limit,
		     store_batch **out, int *n);
void store_batch_list_free(store_batch *v, int n);
/* Cancels the batch's queued jobs (running ones are left to finish: they may be shared
 * with other requests); *cancelled receives the count. STORE_ENOTFOUND. */
int store_batch_cancel(store *st, const char *id, int *cancelled);

/* ---- API keys --------------------------------------------------------------------------- */
typedef struct {
	char id[24];   /* public part of the key ("k" + 12 hex digits) */
	char role[16]; /* "read", "submit", "admin" */
	int rate_per_min; /* requests per minute, 0: the server's default */
	int max_active;   /* queued + running jobs at once, 0: the server's default */
	long long cost_budget;     /* s of estimated cost queued + running, 0: server default */
	long long batch_cases_max; /* batch cases queued + running, 0: the server's default */
	long long revoked_ms; /* 0 unless revoked */
} store_key;

/* A new key: only hash (hex SHA-256 of the whole key) is stored, never the key. */
int store_key_create(store *st, const char *id, const char *hash, const char *role,
		     const char *label, int rate_per_min, int max_active);
/* STORE_ENOTFOUND when no such unrevoked key. */
int store_key_revoke(store *st, const char *id);
/* The key whose hash this is (revoked ones too: check revoked_ms). STORE_ENOTFOUND. */
int store_key_lookup(store *st, const char *hash, store_key *out);
/* Calls each for every key (label may be NULL), oldest first, under the store's lock. */
int store_key_list(store *st, void (*each)(void *ctx, const store_key *k, const char *label,
					   long long created_ms), void *ctx);
/* Queued and running jobs submitted with the key key_id. */
int store_count_active_by(store *st, const char *key_id, long long *n);
/* Records which key submitted a job (first submitter only). */
int store_job_set_submitter(store *st, const char *job_id, const char *key_id);

/* ---- Tenancy: owners and budgets (issue 19) --------------------------------------------
 * The owners relation (table owners: obj_id, key_id, created_at) records which keys own a
 * job, a batch or an upload: the key that made it, and for a job every key whose submission
 * was a cache hit on it (the job_owners relation) and the owner of every batch it is a case
 * of. With auth on, a key sees and uses only what it owns; admin and auth off see all.
 * Objects made before schema 5 (SQLite) / 4 (PostgreSQL) with no recorded submitter have no
 * owner: with auth on only admin sees them. owner NULL (or "") below means "no key": the
 * call behaves as it did before owners existed. */

/* store_job_submit, and when owner is given it becomes an owner of the job (new or cached)
 * in the same transaction; cost_s (the estimated run time) is stored with a new job for the
 * per-key budgets. */
int store_job_submit_owned(store *st, const char *owner, double cost_s, const char *kind,
			   const char *cache_key, const char *canonical, const char *label,
			   int queue_max, store_job *out, int *existing);
/* store_batch_submit; owner (when given) owns the batch and every case's job; each case's
 * cost_s is stored with its new job. */
int store_batch_submit_owned(store *st, const char *owner, const char *label,
			     const char *columns, const store_batch_case *cases, int n,
			     long long batch_queue_max, char id[40], int *n_new, int *n_cached);
/* store_job_list restricted to the jobs owner owns (NULL: every job). */
int store_job_list_owned(store *st, const char *owner, const char *kind, int state,
			 const char *before, int limit, store_job **jobs, int *n);
/* Cancel by one owner: owner NULL cancels outright (store_job_cancel, *cancelled = 1).
 * Otherwise STORE_ENOTFOUND unless owner owns the job; STORE_ECONFLICT when it had ended;
 * else owner stops owning it and the job is cancelled (*cancelled = 1) only when no other
 * owner remains (*cancelled = 0: it runs on for the others). One transaction. */
int store_job_cancel_owned(store *st, const char *id, const char *owner, int *prev_state,
			   int *cancelled);
/* store_batch_cancel; with owner given, only the batch's queued jobs that no other key owns
 * are cancelled (a case shared with someone else's job runs on). */
int store_batch_cancel_owned(store *st, const char *id, const char *owner, int *cancelled);
/* Makes key_id an owner of obj_id (an upload id, typically); idempotent. */
int store_owner_add(store *st, const char *obj_id, const char *key_id);
/* STORE_OK when key_id owns obj_id, STORE_ENOTFOUND when not. */
int store_owner_check(store *st, const char *obj_id, const char *key_id);
/* What a key has queued or running, from the store (so every node of a shared store sees
 * the same): the sum of the estimated costs of the jobs it owns (*cost_s) and the number
 * of its batches' cases (*batch_cases). */
int store_key_usage(store *st, const char *key_id, double *cost_s, long long *batch_cases);
/* A key's own budgets (0: the server's default): key_cost_budget seconds, and
 * key_batch_cases_max. STORE_ENOTFOUND when no such key. */
int store_key_set_budget(store *st, const char *key_id, long long cost_budget_s,
			 long long batch_cases_max);

/* ---- Retention (issue 19) ---------------------------------------------------------------- */
typedef struct {
	long long older_than_ms; /* finished jobs that ended before this (wall ms) go; 0: none */
	long long max_bytes;     /* then the oldest finished jobs until live bytes <= this; 0: off */
	long long uploads_before_ms; /* uploads made before this and named by no job go; 0: none */
	int dry_run;             /* report what would go, remove nothing */
	/* called for each thing removed: what is "job", "batch" or "upload" (may be NULL) */
	void (*each)(void *ctx, const char *what, const char *id);
	void *ctx;
} store_prune_opts;
typedef struct {
	long long jobs, batches, uploads; /* removed (a job's result goes with it) */
	long long bytes_before, bytes_after; /* store_live_bytes before and after */
} store_prune_report;
/* Removes finished jobs that ended before older_than_ms with their results and owners, the
 * batches whose jobs all go, and the uploads (owner records; PostgreSQL: the stored bytes)
 * made before uploads_before_ms that no remaining job names; then, while the live bytes are
 * above max_bytes, the oldest finished jobs. Never a queued or running job, nor any job of
 * a batch that still has one (a batch goes whole or not at all). SQLite frees the pages
 * (incremental vacuum, WAL truncated) so the file shrinks; PostgreSQL VACUUMs. */
int store_prune(store *st, const store_prune_opts *o, store_prune_report *r);
/* Bytes of live data (SQLite: used pages; PostgreSQL: the results', requests' and uploads'
 * bytes), what retain_max_bytes bounds. */
int store_live_bytes(store *st, long long *bytes);
/* STORE_OK when some job's request names the upload id, STORE_ENOTFOUND when none does. */
int store_upload_referenced(store *st, const char *id);

/* ---- Operations -------------------------------------------------------------------------- */
/* Online backup (sqlite3_backup_*) of the live database into a new file at path; the
 * server keeps serving meanwhile. err gets a sentence on failure. */
int store_backup(store *st, const char *path, char *err, size_t errlen);
/* PRAGMA integrity_check: STORE_OK when "ok"; msg receives its first line. */
int store_integrity(store *st, char *msg, size_t cap);
/* Bytes the store takes on disk (*bytes): SQLite the database file's pages and its WAL,
 * PostgreSQL the whole database (pg_database_size). For the /metrics gauge. */
int store_size(store *st, long long *bytes);
/* The schema version this build migrates to (PRAGMA user_version). */
int store_schema_version(void);

/* ---- Backends and shared stores (store.c) ------------------------------------------------ */
/* Opens the store named by url: NULL, "" or "sqlite" is the embedded SQLite database
 * <data_dir>/drilldyn.db (store_open); "postgresql://..." or "postgres://..." is a libpq
 * connection URI of a shared PostgreSQL store (schema migrated under an advisory lock, so
 * nodes starting together migrate once). STORE_EDB with a sentence in err on failure, also
 * when this build has no PostgreSQL support. *out: new handle. */
int store_open_url(const char *url, const char *data_dir, store **out, char *err,
		   size_t errlen);
/* "sqlite" or "postgresql". */
const char *store_backend_name(const store *st);
/* 1 when other drilldyn processes may share this store (PostgreSQL): uploads then live in
 * the store, rates are counted in it, and running jobs of other nodes are never orphans. */
int store_is_shared(const store *st);

/* Uploads in a shared store: content-addressed by id (hex SHA-256 of the bytes).
 * store_upload_put streams the file at path into the store in chunks (never whole in
 * memory); an id stored already is left as it is. store_upload_fetch makes <dir>/<id> a
 * local copy (streamed, its SHA-256 checked against id before it is renamed into place);
 * STORE_ENOTFOUND when the store has no such upload. With the embedded store both only
 * look at <dir>/<id> (put: STORE_OK; fetch: STORE_OK when the file exists). Thread-safe. */
int store_upload_put(store *st, const char *id, const char *path);
int store_upload_fetch(store *st, const char *id, const char *dir);

/* A key's request rate counted in a shared store (a token bucket of per_min tokens a
 * minute, refilled continuously): *wait_s 0 when the request may go on, else the seconds
 * to wait. STORE_ENOTFOUND when the store keeps no rates (embedded: count in-process). */
int store_rate_take(store *st, const char *key_id, int per_min, int *wait_s);

/* Events other nodes announce through a shared store. */
enum { STORE_EVENT_QUEUED = 1, STORE_EVENT_ENDED = 2 };
/* Calls on_event(ctx, event, job_id) from a store thread for each job queued or ended on
 * any node (job_id "" when several: a batch, expired leases, a reconnection). on_event
 * NULL stops the calls (returns once no call runs any more); store_close stops them too.
 * A no-op (STORE_OK) in the embedded store, whose workers notify in-process. */
int store_listen(store *st, void (*on_event)(void *ctx, int event, const char *job_id),
		 void *ctx);

#endif
