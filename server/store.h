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

/* Claims the oldest queued job atomically: it becomes running with a lease held by owner
 * for lease_s seconds, and its attempt counter goes up. STORE_ENOTFOUND when none. */
int store_job_claim(store *st, const char *owner, int lease_s, store_job *out);
/* Extends the lease of a running job held by owner. STORE_ECONFLICT when the lease was
 * lost (the job was cancelled or re-queued). */
int store_job_renew(store *st, const char *id, const char *owner, int lease_s);
/* Progress of a running job held by owner (cheap: not fully durable). */
int store_job_progress(store *st, const char *id, const char *owner, double progress);
/* Ends a running job held by owner: JOB_SUCCEEDED with result_json (stored in the result
 * table in the same transaction), or JOB_FAILED with error_code and error_message.
 * STORE_ECONFLICT when the lease was lost. */
int store_job_finish(store *st, const char *id, const char *owner, int state,
		     const char *result_json, const char *error_code, const char *error_message);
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

#endif
