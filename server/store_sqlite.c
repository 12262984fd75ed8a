/* server/store_sqlite.c: the SQLite backend of the job store (store.h).
 * One connection behind a mutex, prepared statements only, WAL + synchronous=FULL. */
#define STORE_BACKEND_SQLITE /* entry points as store_sqlite_*: store.c dispatches */
#include "store_backend.h"

#include <errno.h>
#include <pthread.h>
#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <time.h>

/* Milliseconds SQLite retries a locked database before reporting busy. */
#define STORE_BUSY_TIMEOUT_MS 5000
/* A group commit with more result bytes than this checkpoints the WAL before and after
 * (an fsync of the database file and one copy of the pages, which the automatic checkpoint
 * would make anyway, against a result of MBs). So committed frames never wait in the WAL
 * for a disk that has filled meanwhile (they could not be copied into a database file that
 * must grow), and on a full disk a failed group's frames are all the WAL holds: a TRUNCATE
 * checkpoint then frees them without writing. */
#define STORE_LARGE_TX_BYTES (1u << 20)

/* Schema migrations: migration i takes user_version i to i + 1. The SQL is portable to
 * PostgreSQL except for the INTEGER PRIMARY KEY (bigserial there). */
static const char *const store_migrations[] = {
	"CREATE TABLE jobs ("
	" seq INTEGER PRIMARY KEY,"
	" id TEXT NOT NULL UNIQUE,"
	" kind TEXT NOT NULL,"
	" cache_key TEXT NOT NULL,"
	" canonical TEXT NOT NULL,"
	" label TEXT,"
	" status TEXT NOT NULL,"
	" progress REAL NOT NULL DEFAULT 0,"
	" attempts INTEGER NOT NULL DEFAULT 0,"
	" created_at INTEGER NOT NULL,"
	" started_at INTEGER,"
	" finished_at INTEGER,"
	" lease_owner TEXT,"
	" lease_expires INTEGER,"
	" error_code TEXT,"
	" error_message TEXT);"
	"CREATE INDEX jobs_status ON jobs(status, seq);"
	"CREATE INDEX jobs_kind ON jobs(kind, seq);"
	"CREATE INDEX jobs_cache ON jobs(cache_key, seq);"
	/* at most one live job per request: the safety net under store_job_submit */
	"CREATE UNIQUE INDEX jobs_cache_live ON jobs(cache_key)"
	" WHERE status IN ('queued','running','succeeded');"
	"CREATE TABLE results ("
	" job_id TEXT PRIMARY KEY REFERENCES jobs(id),"
	" body TEXT NOT NULL);",
	/* 2: batches (DESIGN 5.3, 5.6). batch_seq on a job is the batch it was queued for (0:
	 * interactive), which the claim uses to share the workers fairly; a result's headline
	 * holds the few numbers of a batch's summary table, computed once when the job ends. */
	"ALTER TABLE jobs ADD COLUMN batch_seq INTEGER NOT NULL DEFAULT 0;"
	"CREATE INDEX jobs_claim ON jobs(status, batch_seq, seq);"
	"ALTER TABLE results ADD COLUMN headline TEXT;"
	"CREATE TABLE batches ("
	" seq INTEGER PRIMARY KEY,"
	" id TEXT NOT NULL UNIQUE,"
	" label TEXT,"
	" columns TEXT,"
	" created_at INTEGER NOT NULL,"
	" n_cases INTEGER NOT NULL);"
	"CREATE TABLE batch_jobs ("
	" batch_seq INTEGER NOT NULL REFERENCES batches(seq),"
	" idx INTEGER NOT NULL,"
	" job_id TEXT NOT NULL REFERENCES jobs(id),"
	" cached INTEGER NOT NULL,"
	" inputs TEXT,"
	" PRIMARY KEY (batch_seq, idx));",
	/* 3: API keys, stored only as the SHA-256 of the key; jobs remember the key that
	 * submitted them (running-job quotas) */
	"CREATE TABLE api_keys ("
	" id TEXT PRIMARY KEY,"
	" hash TEXT NOT NULL UNIQUE,"
	" role TEXT NOT NULL,"
	" label TEXT,"
	" rate_per_min INTEGER NOT NULL DEFAULT 0,"
	" max_active INTEGER NOT NULL DEFAULT 0,"
	" created_at INTEGER NOT NULL,"
	" revoked_at INTEGER);"
	"ALTER TABLE jobs ADD COLUMN submitted_by TEXT;"
	"CREATE INDEX jobs_submitter ON jobs(submitted_by, status);",
	/* 4: the request field a failed job's error names (error.path), NULL when none */
	"ALTER TABLE jobs ADD COLUMN error_path TEXT;",
	/* 5: tenancy, budgets, retention (issue 19). owners is the job_owners relation, and
	 * the owner of each batch and upload (obj_id: a job, batch or upload id); a job's
	 * recorded submitter becomes its owner, the jobs of an auth-off past have none (admin
	 * only, with auth on). cost_s: a job's estimated run time, for key_cost_budget; the
	 * keys' own budgets; prune_set: the jobs a prune is removing (empty between prunes). */
	"CREATE TABLE owners ("
	" obj_id TEXT NOT NULL,"
	" key_id TEXT NOT NULL,"
	" created_at INTEGER NOT NULL,"
	" PRIMARY KEY (obj_id, key_id));"
	"CREATE INDEX owners_key ON owners(key_id, obj_id);"
	"INSERT INTO owners (obj_id, key_id, created_at)"
	" SELECT id, submitted_by, created_at FROM jobs WHERE submitted_by IS NOT NULL;"
	"ALTER TABLE jobs ADD COLUMN cost_s REAL NOT NULL DEFAULT 0;"
	"ALTER TABLE api_keys ADD COLUMN cost_budget INTEGER NOT NULL DEFAULT 0;"
	"ALTER TABLE api_keys ADD COLUMN batch_cases_max INTEGER NOT NULL DEFAULT 0;"
	"CREATE INDEX jobs_finished ON jobs(finished_at);"
	"CREATE INDEX batch_jobs_job ON batch_jobs(job_id);"
	"CREATE TABLE prune_set (job_id TEXT PRIMARY KEY);",
};
#define STORE_NMIGRATIONS ((int)(sizeof store_migrations / sizeof store_migrations[0]))

#define JOB_COLS                                                                             \
	"id, kind, cache_key, canonical, label, status, progress, attempts, created_at,"    \
	" started_at, finished_at, error_code, error_message, error_path"
#define JOB_COLS_LIST                                                                        \
	"id, kind, cache_key, NULL, label, status, progress, attempts, created_at,"         \
	" started_at, finished_at, error_code, error_message, error_path"
#define LIVE "('queued','running','succeeded')"

enum {
	Q_BEGIN,
	Q_COMMIT,
	Q_ROLLBACK,
	Q_SYNC_FULL,
	Q_SYNC_NORMAL,
	Q_CHECKPOINT,
	Q_FIND_KEY,
	Q_COUNT_QUEUED,
	Q_COUNT_QUEUED_BATCH,
	Q_PROMOTE,
	Q_INSERT,
	Q_PICK_INTERACTIVE,
	Q_PICK_BATCH,
	Q_BATCH_INSERT,
	Q_BATCH_JOB_INSERT,
	Q_BATCH_GET,
	Q_BATCH_LIST,
	Q_BATCH_ITEMS,
	Q_BATCH_CANCEL,
	Q_KEY_INSERT,
	Q_KEY_REVOKE,
	Q_KEY_LOOKUP,
	Q_KEY_LIST,
	Q_COUNT_ACTIVE_BY,
	Q_SET_SUBMITTER,
	Q_SET_ERROR_PATH,
	Q_GET,
	Q_LIST,
	Q_SEQ_OF,
	Q_CLAIM,
	Q_RENEW,
	Q_PROGRESS,
	Q_FINISH,
	Q_RESULT_INSERT,
	Q_REQUEUE,
	Q_STATUS_OF,
	Q_CANCEL,
	Q_EXPIRE_FAIL,
	Q_EXPIRE_REQUEUE,
	Q_ORPHANS,
	Q_RESULT_GET,
	Q_COUNTS,
	Q_SIZE,
	Q_OWNER_ADD,
	Q_OWNER_CHECK,
	Q_OWNER_OTHERS,
	Q_OWNER_DEL,
	Q_OWNER_ADD_BATCH,
	Q_USAGE_COST,
	Q_USAGE_CASES,
	Q_KEY_BUDGET,
	Q_LIVE_BYTES,
	Q_UPLOAD_REF,
	Q_PRUNE_AGE,
	Q_PRUNE_OLDEST,
	Q_PRUNE_KEEP,
	Q_PRUNE_LIST_JOBS,
	Q_PRUNE_LIST_BATCHES,
	Q_PRUNE_DEL_BATCH_OWNERS,
	Q_PRUNE_DEL_RESULTS,
	Q_PRUNE_DEL_OWNERS,
	Q_PRUNE_DEL_BATCH_JOBS,
	Q_PRUNE_DEL_BATCHES,
	Q_PRUNE_DEL_JOBS,
	Q_PRUNE_CLEAR,
	Q_PRUNE_LIST_UPLOADS,
	Q_PRUNE_DEL_UPLOAD,
	Q_INCR_VACUUM,
	Q_N
};

/* A finished job no live batch (one with a queued or running job) needs: prunable. */
#define PRUNE_FREE                                                                           	"status IN ('succeeded','failed','cancelled') AND NOT EXISTS (SELECT 1 FROM batch_jobs" 	" bj JOIN batch_jobs b2 ON b2.batch_seq = bj.batch_seq JOIN jobs j2 ON j2.id = b2.job_id" 	" WHERE bj.job_id = jobs.id AND j2.status IN ('queued','running'))"

static const char *const store_sql[Q_N] = {
	[Q_BEGIN] = "BEGIN IMMEDIATE",
	[Q_COMMIT] = "COMMIT",
	[Q_ROLLBACK] = "ROLLBACK",
	[Q_SYNC_FULL] = "PRAGMA synchronous=FULL",
	[Q_SYNC_NORMAL] = "PRAGMA synchronous=NORMAL",
	/* after a write that failed on a full disk: the WAL keeps the frames it had grown to
	 * (the failed transaction's included); copying it back and truncating it to 0 bytes
	 * gives that space back to the small writes (a job failed insufficient_storage) */
	[Q_CHECKPOINT] = "PRAGMA wal_checkpoint(TRUNCATE)",
	[Q_FIND_KEY] = "SELECT " JOB_COLS " FROM jobs WHERE cache_key = ?1 AND status IN " LIVE
		       " ORDER BY seq DESC LIMIT 1",
	/* queue_max counts interactive jobs, batch_queue_max batch jobs: a 10 000-case batch
	 * must not make single jobs 503 */
	[Q_COUNT_QUEUED] = "SELECT count(*) FROM jobs WHERE status = 'queued' AND batch_seq = 0",
	[Q_COUNT_QUEUED_BATCH] = "SELECT count(*) FROM jobs WHERE status = 'queued' AND batch_seq > 0",
	/* someone asks interactively for a job a batch queued: it runs at interactive turns */
	[Q_PROMOTE] = "UPDATE jobs SET batch_seq = 0 WHERE id = ?1 AND status = 'queued'",
	[Q_INSERT] = "INSERT INTO jobs (id, kind, cache_key, canonical, label, status, progress,"
		     " attempts, created_at, batch_seq, cost_s) VALUES (?1, ?2, ?3, ?4, ?5,"
		     " 'queued', 0, 0, ?6, ?7, ?8)",
	[Q_PICK_INTERACTIVE] = "SELECT seq, batch_seq FROM jobs WHERE status = 'queued' AND"
			       " batch_seq = 0 ORDER BY seq LIMIT 1",
	/* round-robin over batches: the oldest queued job of the next batch after ?1 */
	[Q_PICK_BATCH] = "SELECT seq, batch_seq FROM jobs WHERE status = 'queued' AND"
			 " batch_seq > ?1 ORDER BY batch_seq, seq LIMIT 1",
	[Q_KEY_INSERT] = "INSERT INTO api_keys (id, hash, role, label, rate_per_min, max_active,"
			 " created_at) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
	[Q_KEY_REVOKE] = "UPDATE api_keys SET revoked_at = ?2 WHERE id = ?1 AND revoked_at IS NULL",
	[Q_KEY_LOOKUP] = "SELECT id, role, rate_per_min, max_active, revoked_at, cost_budget,"
			 " batch_cases_max FROM api_keys WHERE hash = ?1",
	[Q_KEY_LIST] = "SELECT id, role, label, rate_per_min, max_active, created_at, revoked_at,"
		       " cost_budget, batch_cases_max FROM api_keys ORDER BY created_at, id",
	[Q_COUNT_ACTIVE_BY] = "SELECT count(*) FROM jobs WHERE submitted_by = ?1 AND"
			      " status IN ('queued','running')",
	[Q_SET_SUBMITTER] = "UPDATE jobs SET submitted_by = ?2 WHERE id = ?1 AND submitted_by IS NULL",
	[Q_SET_ERROR_PATH] = "UPDATE jobs SET error_path = ?2 WHERE id = ?1",
	[Q_BATCH_INSERT] = "INSERT INTO batches (id, label, columns, created_at, n_cases)"
			   " VALUES (?1, ?2, ?3, ?4, ?5)",
	[Q_BATCH_JOB_INSERT] = "INSERT INTO batch_jobs (batch_seq, idx, job_id, cached, inputs)"
			       " VALUES (?1, ?2, ?3, ?4, ?5)",
	[Q_BATCH_GET] = "SELECT seq, id, label, columns, created_at, n_cases FROM batches"
			" WHERE id = ?1",
	[Q_BATCH_LIST] = "SELECT b.seq, b.id, b.label, b.columns, b.created_at, b.n_cases,"
			 " (SELECT count(*) FROM batch_jobs bj JOIN jobs j ON j.id = bj.job_id"
			 " WHERE bj.batch_seq = b.seq AND j.status IN ('succeeded','failed','cancelled'))"
			 " FROM batches b WHERE (?1 IS NULL OR b.seq < (SELECT seq FROM batches WHERE id = ?1))"
			 " AND (?2 IS NULL OR EXISTS (SELECT 1 FROM owners o WHERE o.obj_id = b.id"
			 " AND o.key_id = ?2)) ORDER BY b.seq DESC LIMIT ?3",
	[Q_BATCH_ITEMS] = "SELECT b.idx, b.job_id, b.cached, b.inputs, j.kind, j.status,"
			  " j.progress, j.label, j.error_code, j.error_message, r.headline"
			  " FROM batch_jobs b JOIN jobs j ON j.id = b.job_id"
			  " LEFT JOIN results r ON r.job_id = b.job_id"
			  " WHERE b.batch_seq = ?1 ORDER BY b.idx",
	[Q_BATCH_CANCEL] = "UPDATE jobs SET status = 'cancelled', finished_at = ?2,"
			   " lease_owner = NULL, lease_expires = NULL, error_code = 'cancelled',"
			   " error_message = 'cancelled with its batch'"
			   " WHERE status = 'queued' AND id IN"
			   " (SELECT job_id FROM batch_jobs WHERE batch_seq = ?1)"
			   " AND (?3 IS NULL OR NOT EXISTS (SELECT 1 FROM owners o"
			   " WHERE o.obj_id = jobs.id AND o.key_id <> ?3))",
	[Q_GET] = "SELECT " JOB_COLS " FROM jobs WHERE id = ?1",
	[Q_LIST] = "SELECT " JOB_COLS_LIST " FROM jobs WHERE (?1 IS NULL OR kind = ?1)"
		   " AND (?2 IS NULL OR status = ?2) AND (?3 IS NULL OR seq < ?3)"
		   " AND (?5 IS NULL OR EXISTS (SELECT 1 FROM owners o WHERE o.obj_id = jobs.id"
		   " AND o.key_id = ?5)) ORDER BY seq DESC LIMIT ?4",
	[Q_SEQ_OF] = "SELECT seq FROM jobs WHERE id = ?1",
	/* PostgreSQL: the inner SELECT gets FOR UPDATE SKIP LOCKED so nodes never collide */
	[Q_CLAIM] = "UPDATE jobs SET status = 'running', lease_owner = ?1, lease_expires = ?2,"
		    " attempts = attempts + 1, started_at = ?3, progress = 0"
		    " WHERE seq = ?4 AND status = 'queued' RETURNING " JOB_COLS,
	[Q_RENEW] = "UPDATE jobs SET lease_expires = ?3 WHERE id = ?1 AND lease_owner = ?2"
		    " AND status = 'running'",
	[Q_PROGRESS] = "UPDATE jobs SET progress = ?3 WHERE id = ?1 AND lease_owner = ?2"
		       " AND status = 'running'",
	[Q_FINISH] = "UPDATE jobs SET status = ?3, progress = CASE WHEN ?3 = 'succeeded' THEN 1"
		     " ELSE progress END, finished_at = ?4, lease_owner = NULL,"
		     " lease_expires = NULL, error_code = ?5, error_message = ?6"
		     " WHERE id = ?1 AND lease_owner = ?2 AND status = 'running'",
	[Q_RESULT_INSERT] = "INSERT INTO results (job_id, body, headline) VALUES (?1, ?2, ?3)",
	[Q_REQUEUE] = "UPDATE jobs SET status = 'queued', lease_owner = NULL, lease_expires = NULL,"
		      " started_at = NULL, progress = 0, attempts = CASE WHEN ?3 = 0 AND"
		      " attempts > 0 THEN attempts - 1 ELSE attempts END"
		      " WHERE id = ?1 AND lease_owner = ?2 AND status = 'running'",
	[Q_STATUS_OF] = "SELECT status FROM jobs WHERE id = ?1",
	[Q_CANCEL] = "UPDATE jobs SET status = 'cancelled', finished_at = ?2, lease_owner = NULL,"
		     " lease_expires = NULL, error_code = 'cancelled',"
		     " error_message = 'cancelled by request'"
		     " WHERE id = ?1 AND status IN ('queued','running')",
	[Q_EXPIRE_FAIL] = "UPDATE jobs SET status = 'failed', finished_at = ?1, lease_owner = NULL,"
			  " lease_expires = NULL, error_code = 'worker_lost',"
			  " error_message = 'the worker running this job was lost ' ||"
			  " attempts || ' times (lease expired)'"
			  " WHERE status = 'running' AND lease_expires < ?1 AND attempts >= ?2",
	[Q_EXPIRE_REQUEUE] = "UPDATE jobs SET status = 'queued', lease_owner = NULL,"
			     " lease_expires = NULL, started_at = NULL, progress = 0"
			     " WHERE status = 'running' AND lease_expires < ?1",
	[Q_ORPHANS] = "UPDATE jobs SET status = 'queued', lease_owner = NULL, lease_expires = NULL,"
		      " started_at = NULL, progress = 0,"
		      " attempts = CASE WHEN attempts > 0 THEN attempts - 1 ELSE 0 END"
		      " WHERE status = 'running' AND (lease_owner IS NULL OR lease_owner <> ?1)",
	[Q_RESULT_GET] = "SELECT body FROM results WHERE job_id = ?1",
	[Q_COUNTS] = "SELECT status, count(*) FROM jobs GROUP BY status",
	[Q_SIZE] = "SELECT c.page_count * s.page_size FROM pragma_page_count() c,"
		   " pragma_page_size() s",
	[Q_OWNER_ADD] = "INSERT INTO owners (obj_id, key_id, created_at) VALUES (?1, ?2, ?3)"
			" ON CONFLICT DO NOTHING",
	[Q_OWNER_CHECK] = "SELECT count(*) FROM owners WHERE obj_id = ?1 AND key_id = ?2",
	[Q_OWNER_OTHERS] = "SELECT count(*) FROM owners WHERE obj_id = ?1 AND key_id <> ?2",
	[Q_OWNER_DEL] = "DELETE FROM owners WHERE obj_id = ?1 AND key_id = ?2",
	/* the owner of a batch owns each of its cases' jobs */
	[Q_OWNER_ADD_BATCH] = "INSERT INTO owners (obj_id, key_id, created_at) SELECT DISTINCT"
			      " job_id, ?2, ?3 FROM batch_jobs WHERE batch_seq = ?1"
			      " ON CONFLICT DO NOTHING",
	[Q_USAGE_COST] = "SELECT coalesce(sum(j.cost_s), 0) FROM owners o JOIN jobs j ON"
			 " j.id = o.obj_id WHERE o.key_id = ?1 AND j.status IN ('queued','running')",
	[Q_USAGE_CASES] = "SELECT count(*) FROM owners o JOIN batches b ON b.id = o.obj_id"
			  " JOIN batch_jobs bj ON bj.batch_seq = b.seq JOIN jobs j ON j.id = bj.job_id"
			  " WHERE o.key_id = ?1 AND j.status IN ('queued','running')",
	[Q_KEY_BUDGET] = "UPDATE api_keys SET cost_budget = ?2, batch_cases_max = ?3 WHERE id = ?1",
	[Q_LIVE_BYTES] = "SELECT (c.page_count - f.freelist_count) * s.page_size FROM"
			 " pragma_page_count() c, pragma_freelist_count() f, pragma_page_size() s",
	[Q_UPLOAD_REF] = "SELECT 1 FROM jobs WHERE instr(canonical, ?1) > 0 LIMIT 1",
	/* retention (store_prune): prune_set holds the jobs going. A job a live batch (one
	 * with a queued or running job) needs is never marked; Q_PRUNE_KEEP, run until it
	 * changes nothing, unmarks every job of a batch that keeps some job, so a batch goes
	 * whole or not at all */
[Q_PRUNE_AGE] = "INSERT INTO prune_set (job_id) SELECT id FROM jobs WHERE finished_at < ?1"
			" AND " PRUNE_FREE " ON CONFLICT DO NOTHING",
	[Q_PRUNE_OLDEST] = "INSERT INTO prune_set (job_id) SELECT id FROM jobs WHERE " PRUNE_FREE
			   " ORDER BY finished_at, seq LIMIT ?1 ON CONFLICT DO NOTHING",
	[Q_PRUNE_KEEP] = "DELETE FROM prune_set WHERE job_id IN (SELECT bj.job_id FROM batch_jobs"
			 " bj WHERE bj.batch_seq IN (SELECT b2.batch_seq FROM batch_jobs b2 WHERE"
			 " b2.job_id NOT IN (SELECT job_id FROM prune_set)))",
	[Q_PRUNE_LIST_JOBS] = "SELECT job_id FROM prune_set ORDER BY job_id",
	[Q_PRUNE_LIST_BATCHES] = "SELECT DISTINCT b.id FROM batches b JOIN batch_jobs bj ON"
				 " bj.batch_seq = b.seq JOIN prune_set p ON p.job_id = bj.job_id",
	[Q_PRUNE_DEL_BATCH_OWNERS] = "DELETE FROM owners WHERE obj_id IN (SELECT b.id FROM"
				     " batches b JOIN batch_jobs bj ON bj.batch_seq = b.seq JOIN"
				     " prune_set p ON p.job_id = bj.job_id)",
	[Q_PRUNE_DEL_RESULTS] = "DELETE FROM results WHERE job_id IN (SELECT job_id FROM prune_set)",
	[Q_PRUNE_DEL_OWNERS] = "DELETE FROM owners WHERE obj_id IN (SELECT job_id FROM prune_set)",
	[Q_PRUNE_DEL_BATCH_JOBS] = "DELETE FROM batch_jobs WHERE job_id IN"
				   " (SELECT job_id FROM prune_set)",
	[Q_PRUNE_DEL_BATCHES] = "DELETE FROM batches WHERE NOT EXISTS (SELECT 1 FROM batch_jobs bj"
				" WHERE bj.batch_seq = batches.seq)",
	[Q_PRUNE_DEL_JOBS] = "DELETE FROM jobs WHERE id IN (SELECT job_id FROM prune_set)",
	[Q_PRUNE_CLEAR] = "DELETE FROM prune_set",
	/* an upload is an owners row whose id is 64 hex digits (the file is in --data) */
	[Q_PRUNE_LIST_UPLOADS] = "SELECT obj_id FROM owners WHERE length(obj_id) = 64 GROUP BY"
				 " obj_id HAVING max(created_at) < ?1 AND NOT EXISTS (SELECT 1 FROM"
				 " jobs WHERE instr(jobs.canonical, owners.obj_id) > 0)",
	[Q_PRUNE_DEL_UPLOAD] = "DELETE FROM owners WHERE obj_id = ?1",
	[Q_INCR_VACUUM] = "PRAGMA incremental_vacuum",
};

struct store {
	const store_ops *ops; /* first: all that store.c reads */
	sqlite3 *db;
	sqlite3_stmt *q[Q_N];
	pthread_mutex_t lock;
	/* fair claiming (under lock): whose turn it is, and the batch served last */
	int turn_batch;
	long long last_batch;
};

static const char *const store_state_names[JOB_NSTATES] = {
	"queued", "running", "succeeded", "failed", "cancelled"};

const char *store_state_name(int state)
{
	return state >= 0 && state < JOB_NSTATES ? store_state_names[state] : "unknown";
}

int store_state_parse(const char *s)
{
	for (int i = 0; s && i < JOB_NSTATES; i++)
		if (strcmp(s, store_state_names[i]) == 0)
			return i;
	return -1;
}

int store_state_final(int state)
{
	return state == JOB_SUCCEEDED || state == JOB_FAILED || state == JOB_CANCELLED;
}

const char *store_strerror(int status)
{
	static const char *const msg[STORE_NSTATUS] = {
		[STORE_OK] = "success",
		[STORE_ENOTFOUND] = "no such job",
		[STORE_ECONFLICT] = "the job is not in a state that allows this",
		[STORE_EFULL] = "the job queue is full",
		[STORE_EDB] = "the database failed",
		[STORE_ENOMEM] = "out of memory",
		[STORE_ENOSPACE] = "the disk holding the database is full",
		[STORE_EUNAVAILABLE] = "the database cannot be reached now; retry later",
	};
	return status >= 0 && status < STORE_NSTATUS ? msg[status] : "unknown store status";
}

static long long store_now_ms(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_REALTIME, &ts);
	return (long long)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

static char *store_strdup_col(sqlite3_stmt *s, int col)
{
	const unsigned char *t = sqlite3_column_text(s, col);
	return t ? strdup((const char *)t) : NULL;
}

static void store_copy_col(sqlite3_stmt *s, int col, char *dst, size_t cap)
{
	const unsigned char *t = sqlite3_column_text(s, col);
	snprintf(dst, cap, "%s", t ? (const char *)t : "");
}

void store_job_clear(store_job *j)
{
	if (!j)
		return;
	free(j->canonical);
	free(j->label);
	free(j->error_message);
	memset(j, 0, sizeof *j);
}

/* Reads a row of JOB_COLS into *j (cleared first). */
static int store_row_job(sqlite3_stmt *s, store_job *j)
{
	memset(j, 0, sizeof *j);
	store_copy_col(s, 0, j->id, sizeof j->id);
	store_copy_col(s, 1, j->kind, sizeof j->kind);
	store_copy_col(s, 2, j->cache_key, sizeof j->cache_key);
	j->canonical = store_strdup_col(s, 3);
	j->label = store_strdup_col(s, 4);
	j->state = store_state_parse((const char *)sqlite3_column_text(s, 5));
	j->progress = sqlite3_column_double(s, 6);
	j->attempts = sqlite3_column_int(s, 7);
	j->created_ms = sqlite3_column_int64(s, 8);
	j->started_ms = sqlite3_column_int64(s, 9);
	j->finished_ms = sqlite3_column_int64(s, 10);
	store_copy_col(s, 11, j->error_code, sizeof j->error_code);
	j->error_message = store_strdup_col(s, 12);
	store_copy_col(s, 13, j->error_path, sizeof j->error_path);
	if ((sqlite3_column_type(s, 3) != SQLITE_NULL && !j->canonical) ||
	    (sqlite3_column_type(s, 4) != SQLITE_NULL && !j->label) ||
	    (sqlite3_column_type(s, 12) != SQLITE_NULL && !j->error_message)) {
		store_job_clear(j);
		return STORE_ENOMEM;
	}
	return STORE_OK;
}

/* Runs a statement that returns no rows; resets it. */
static int store_exec(store *st, int q)
{
	int rc = sqlite3_step(st->q[q]);
	sqlite3_reset(st->q[q]);
	sqlite3_clear_bindings(st->q[q]);
	if (rc == SQLITE_DONE || rc == SQLITE_ROW)
		return STORE_OK;
	/* a full disk (or RLIMIT_FSIZE) is the operator's to fix, not corruption: say so */
	return (rc & 0xff) == SQLITE_FULL || rc == SQLITE_IOERR_WRITE ? STORE_ENOSPACE : STORE_EDB;
}

static void store_done(store *st, int q)
{
	sqlite3_reset(st->q[q]);
	sqlite3_clear_bindings(st->q[q]);
}

static void store_bind_text(sqlite3_stmt *s, int i, const char *t)
{
	if (t)
		sqlite3_bind_text(s, i, t, -1, SQLITE_TRANSIENT);
	else
		sqlite3_bind_null(s, i);
}

static int store_migrate(sqlite3 *db, char *err, size_t errlen)
{
	int result = STORE_EDB;
	sqlite3_stmt *s = NULL;
	int version = -1, in_tx = 0;
	char *msg = NULL;

	/* the version is read inside the write transaction: two processes opening a new
	 * database at once migrate it once (the second waits, then finds it current) */
	if (sqlite3_exec(db, "BEGIN IMMEDIATE", NULL, NULL, &msg) != SQLITE_OK) {
		snprintf(err, errlen, "cannot lock the database to migrate it: %s",
			 msg ? msg : sqlite3_errmsg(db));
		goto out;
	}
	in_tx = 1;
	if (sqlite3_prepare_v2(db, "PRAGMA user_version", -1, &s, NULL) != SQLITE_OK ||
	    sqlite3_step(s) != SQLITE_ROW)
		goto out;
	version = sqlite3_column_int(s, 0);
	sqlite3_finalize(s);
	s = NULL;
	if (version > STORE_NMIGRATIONS) {
		snprintf(err, errlen, "database schema version %d is newer than this server (%d)",
			 version, STORE_NMIGRATIONS);
		goto out;
	}
	/* every migration and its version bump commit together (DDL is transactional) */
	for (int v = version; v < STORE_NMIGRATIONS; v++) {
		char pragma[64];
		snprintf(pragma, sizeof pragma, "PRAGMA user_version = %d", v + 1);
		if (sqlite3_exec(db, store_migrations[v], NULL, NULL, &msg) != SQLITE_OK ||
		    sqlite3_exec(db, pragma, NULL, NULL, &msg) != SQLITE_OK) {
			snprintf(err, errlen, "migration to schema %d failed: %s", v + 1,
				 msg ? msg : sqlite3_errmsg(db));
			goto out;
		}
	}
	if (sqlite3_exec(db, "COMMIT", NULL, NULL, &msg) != SQLITE_OK) {
		snprintf(err, errlen, "migration commit failed: %s", msg ? msg : sqlite3_errmsg(db));
		goto out;
	}
	in_tx = 0;
	result = STORE_OK;
out:
	if (in_tx)
		sqlite3_exec(db, "ROLLBACK", NULL, NULL, NULL);
	sqlite3_free(msg);
	sqlite3_finalize(s);
	return result;
}

int store_open(const char *path, store **out, char *err, size_t errlen)
{
	int result = STORE_EDB;
	store *st = calloc(1, sizeof *st);
	char *msg = NULL;

	*out = NULL;
	snprintf(err, errlen, "%s", "");
	if (!st) {
		result = STORE_ENOMEM;
		goto out;
	}
	st->ops = &store_sqlite_ops;
	pthread_mutex_init(&st->lock, NULL);
	if (sqlite3_open_v2(path, &st->db,
			    SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX,
			    NULL) != SQLITE_OK) {
		snprintf(err, errlen, "cannot open %s: %s", path,
			 st->db ? sqlite3_errmsg(st->db) : "out of memory");
		goto out;
	}
	sqlite3_busy_timeout(st->db, STORE_BUSY_TIMEOUT_MS);
	sqlite3_extended_result_codes(st->db, 1);
	/* Connection setup, not data: the only SQL that is not a prepared statement. */
	if (sqlite3_exec(st->db,
			 /* auto_vacuum before the first table: a pruned database gives its
			  * pages back (store_prune; an older file is converted there) */
			 "PRAGMA auto_vacuum=INCREMENTAL; PRAGMA journal_mode=WAL;"
			 " PRAGMA synchronous=FULL; PRAGMA foreign_keys=ON;",
			 NULL, NULL, &msg) != SQLITE_OK) {
		snprintf(err, errlen, "cannot configure %s: %s", path, msg ? msg : "?");
		goto out;
	}
	if (store_migrate(st->db, err, errlen) != STORE_OK)
		goto out;
	/* a WAL left large by the last run (a crash, a full disk) is folded back at start */
	sqlite3_exec(st->db, "PRAGMA wal_checkpoint(TRUNCATE)", NULL, NULL, NULL);
	for (int i = 0; i < Q_N; i++) {
		if (sqlite3_prepare_v3(st->db, store_sql[i], -1, SQLITE_PREPARE_PERSISTENT,
				       &st->q[i], NULL) != SQLITE_OK) {
			snprintf(err, errlen, "cannot prepare statement %d: %s", i,
				 sqlite3_errmsg(st->db));
			goto out;
		}
	}
	*out = st;
	st = NULL;
	result = STORE_OK;
out:
	sqlite3_free(msg);
	store_close(st);
	return result;
}

void store_close(store *st)
{
	if (!st)
		return;
	for (int i = 0; i < Q_N; i++)
		sqlite3_finalize(st->q[i]);
	if (st->db)
		sqlite3_close(st->db);
	pthread_mutex_destroy(&st->lock);
	free(st);
}

static int store_new_id(char id[40])
{
	return store_random_id(id, 'j');
}

static int store_find_key_locked(store *st, const char *cache_key, store_job *out)
{
	sqlite3_stmt *s = st->q[Q_FIND_KEY];
	int result;
	store_bind_text(s, 1, cache_key);
	int rc = sqlite3_step(s);
	if (rc == SQLITE_ROW)
		result = store_row_job(s, out);
	else
		result = rc == SQLITE_DONE ? STORE_ENOTFOUND : STORE_EDB;
	store_done(st, Q_FIND_KEY);
	return result;
}

static int store_get_locked(store *st, const char *id, store_job *out)
{
	sqlite3_stmt *s = st->q[Q_GET];
	int result;
	store_bind_text(s, 1, id);
	int rc = sqlite3_step(s);
	if (rc == SQLITE_ROW)
		result = store_row_job(s, out);
	else
		result = rc == SQLITE_DONE ? STORE_ENOTFOUND : STORE_EDB;
	store_done(st, Q_GET);
	return result;
}

/* owner (when given) owns obj_id from now. Under lock. */
static int store_owner_add_locked(store *st, const char *obj_id, const char *owner)
{
	if (!owner)
		return STORE_OK;
	sqlite3_stmt *s = st->q[Q_OWNER_ADD];
	store_bind_text(s, 1, obj_id);
	store_bind_text(s, 2, owner);
	sqlite3_bind_int64(s, 3, store_now_ms());
	return store_exec(st, Q_OWNER_ADD);
}

int store_job_submit_owned(store *st, const char *owner, double cost_s, const char *kind,
			   const char *cache_key, const char *canonical, const char *label,
			   int queue_max, store_job *out, int *existing)
{
	int result;
	int in_tx = 0;
	char id[40];

	memset(out, 0, sizeof *out);
	*existing = 0;
	pthread_mutex_lock(&st->lock);
	if ((result = store_exec(st, Q_BEGIN)) != STORE_OK)
		goto out;
	in_tx = 1;
	result = store_find_key_locked(st, cache_key, out);
	if (result == STORE_OK) {
		*existing = 1;
		if (out->state == JOB_QUEUED) {
			store_bind_text(st->q[Q_PROMOTE], 1, out->id);
			result = store_exec(st, Q_PROMOTE);
		}
		if (result == STORE_OK) /* a cache hit: one more owner of the job */
			result = store_owner_add_locked(st, out->id, owner);
		goto out;
	}
	if (result != STORE_ENOTFOUND)
		goto out;
	sqlite3_stmt *c = st->q[Q_COUNT_QUEUED];
	if (sqlite3_step(c) != SQLITE_ROW) {
		store_done(st, Q_COUNT_QUEUED);
		result = STORE_EDB;
		goto out;
	}
	long long queued = sqlite3_column_int64(c, 0);
	store_done(st, Q_COUNT_QUEUED);
	if (queued >= queue_max) {
		result = STORE_EFULL;
		goto out;
	}
	if ((result = store_new_id(id)) != STORE_OK)
		goto out;
	sqlite3_stmt *s = st->q[Q_INSERT];
	store_bind_text(s, 1, id);
	store_bind_text(s, 2, kind);
	store_bind_text(s, 3, cache_key);
	store_bind_text(s, 4, canonical);
	store_bind_text(s, 5, label);
	sqlite3_bind_int64(s, 6, store_now_ms());
	sqlite3_bind_int64(s, 7, 0);
	sqlite3_bind_double(s, 8, cost_s);
	if ((result = store_exec(st, Q_INSERT)) != STORE_OK)
		goto out;
	if ((result = store_owner_add_locked(st, id, owner)) != STORE_OK)
		goto out;
	/* the commit is durable (synchronous=FULL) before the client hears of the job */
	if ((result = store_exec(st, Q_COMMIT)) != STORE_OK)
		goto out;
	in_tx = 0;
	result = store_get_locked(st, id, out);
out:
	if (in_tx) {
		if (result == STORE_OK)
			result = store_exec(st, Q_COMMIT);
		else
			store_exec(st, Q_ROLLBACK);
	}
	if (result != STORE_OK) {
		store_job_clear(out);
		*existing = 0;
	}
	pthread_mutex_unlock(&st->lock);
	return result;
}

int store_job_find_by_key(store *st, const char *cache_key, store_job *out)
{
	pthread_mutex_lock(&st->lock);
	int result = store_find_key_locked(st, cache_key, out);
	pthread_mutex_unlock(&st->lock);
	return result;
}

int store_job_get(store *st, const char *id, store_job *out)
{
	pthread_mutex_lock(&st->lock);
	int result = store_get_locked(st, id, out);
	pthread_mutex_unlock(&st->lock);
	return result;
}

void store_job_list_free(store_job *jobs, int n)
{
	for (int i = 0; jobs && i < n; i++)
		store_job_clear(&jobs[i]);
	free(jobs);
}

int store_job_list_owned(store *st, const char *owner, const char *kind, int state,
			 const char *before, int limit, store_job **jobs, int *n)
{
	int result = STORE_OK;
	store_job *v = NULL;
	int count = 0;

	*jobs = NULL;
	*n = 0;
	if (limit < 1)
		limit = 1;
	pthread_mutex_lock(&st->lock);
	sqlite3_stmt *s = st->q[Q_LIST];
	if (before) {
		sqlite3_stmt *q = st->q[Q_SEQ_OF];
		store_bind_text(q, 1, before);
		int rc = sqlite3_step(q);
		if (rc == SQLITE_ROW)
			sqlite3_bind_int64(s, 3, sqlite3_column_int64(q, 0));
		store_done(st, Q_SEQ_OF);
		if (rc != SQLITE_ROW) {
			result = rc == SQLITE_DONE ? STORE_ENOTFOUND : STORE_EDB;
			goto out;
		}
	} else {
		sqlite3_bind_null(s, 3);
	}
	store_bind_text(s, 1, kind);
	store_bind_text(s, 2, state >= 0 ? store_state_name(state) : NULL);
	sqlite3_bind_int(s, 4, limit);
	store_bind_text(s, 5, owner);
	v = calloc((size_t)limit, sizeof *v);
	if (!v) {
		result = STORE_ENOMEM;
		goto out;
	}
	int rc = SQLITE_DONE;
	while (count < limit && (rc = sqlite3_step(s)) == SQLITE_ROW) {
		if ((result = store_row_job(s, &v[count])) != STORE_OK)
			goto out;
		count++;
	}
	if (count < limit && rc != SQLITE_DONE)
		result = STORE_EDB;
out:
	store_done(st, Q_LIST);
	pthread_mutex_unlock(&st->lock);
	if (result == STORE_OK) {
		*jobs = v;
		*n = count;
	} else {
		store_job_list_free(v, count);
	}
	return result;
}

/* One pick statement: the seq (and batch) of a queued job, or -1. */
static long long store_pick_one(store *st, int q, long long after, long long *batch_seq)
{
	long long seq = -1;
	if (q == Q_PICK_BATCH)
		sqlite3_bind_int64(st->q[q], 1, after);
	if (sqlite3_step(st->q[q]) == SQLITE_ROW) {
		seq = sqlite3_column_int64(st->q[q], 0);
		*batch_seq = sqlite3_column_int64(st->q[q], 1);
	}
	store_done(st, q);
	return seq;
}

/* The next batch job round-robin: the first batch after the one served last, wrapping. */
static long long store_pick_batch(store *st, long long *batch_seq)
{
	long long seq = store_pick_one(st, Q_PICK_BATCH, st->last_batch, batch_seq);
	if (seq < 0 && st->last_batch > 0)
		seq = store_pick_one(st, Q_PICK_BATCH, 0, batch_seq);
	return seq;
}

/* The seq of the next job to claim, -1 when none: interactive jobs and batches take
 * turns, and batches take turns among themselves, so a 10 000-case batch neither starves
 * single jobs nor a later, smaller batch. Under st->lock. */
static long long store_pick_locked(store *st, long long *batch_seq)
{
	long long seq;
	if (st->turn_batch) {
		seq = store_pick_batch(st, batch_seq);
		if (seq < 0)
			seq = store_pick_one(st, Q_PICK_INTERACTIVE, 0, batch_seq);
	} else {
		seq = store_pick_one(st, Q_PICK_INTERACTIVE, 0, batch_seq);
		if (seq < 0)
			seq = store_pick_batch(st, batch_seq);
	}
	return seq;
}

/* Claims the next job in fair order into *out. Under st->lock; STORE_ENOTFOUND when none. */
static int store_claim_locked(store *st, const char *owner, int lease_s, long long now,
			      store_job *out)
{
	int result;
	long long batch_seq = 0;
	memset(out, 0, sizeof *out);
	long long seq = store_pick_locked(st, &batch_seq);
	if (seq < 0)
		return STORE_ENOTFOUND;
	sqlite3_stmt *s = st->q[Q_CLAIM];
	store_bind_text(s, 1, owner);
	sqlite3_bind_int64(s, 2, now + (long long)lease_s * 1000);
	sqlite3_bind_int64(s, 3, now);
	sqlite3_bind_int64(s, 4, seq);
	int rc = sqlite3_step(s);
	if (rc == SQLITE_ROW) {
		result = store_row_job(s, out);
		/* RETURNING: the update is done (and committed) only once stepped to the end */
		if (sqlite3_step(s) != SQLITE_DONE && result == STORE_OK)
			result = STORE_EDB;
	} else {
		result = rc == SQLITE_DONE ? STORE_ENOTFOUND : STORE_EDB;
	}
	store_done(st, Q_CLAIM);
	if (result == STORE_OK) {
		/* the other side's turn next */
		st->turn_batch = batch_seq == 0;
		if (batch_seq > 0)
			st->last_batch = batch_seq;
	} else {
		store_job_clear(out);
	}
	return result;
}

int store_job_claim(store *st, const char *owner, int lease_s, store_job *out)
{
	pthread_mutex_lock(&st->lock);
	int result = store_claim_locked(st, owner, lease_s, store_now_ms(), out);
	pthread_mutex_unlock(&st->lock);
	return result;
}

int store_job_claim_many(store *st, const char *owner, int lease_s, int max, store_job *out,
			 int *n)
{
	int result;
	int in_tx = 0, turn = 0;
	long long last = 0, now = store_now_ms();
	*n = 0;
	pthread_mutex_lock(&st->lock);
	turn = st->turn_batch;
	last = st->last_batch;
	/* a lost claim leaves the job queued (or leased, which recovery undoes): no fsync */
	store_exec(st, Q_SYNC_NORMAL);
	if ((result = store_exec(st, Q_BEGIN)) != STORE_OK)
		goto out;
	in_tx = 1;
	while (*n < max) {
		result = store_claim_locked(st, owner, lease_s, now, &out[*n]);
		if (result != STORE_OK)
			break;
		(*n)++;
	}
	if (result == STORE_ENOTFOUND && *n > 0)
		result = STORE_OK;
	if (result != STORE_OK)
		goto out;
	result = store_exec(st, Q_COMMIT);
	in_tx = result != STORE_OK;
out:
	if (in_tx)
		store_exec(st, Q_ROLLBACK);
	store_exec(st, Q_SYNC_FULL);
	if (result != STORE_OK) {
		for (int i = 0; i < *n; i++)
			store_job_clear(&out[i]);
		*n = 0;
		/* nothing was claimed: the turn is where it was */
		st->turn_batch = turn;
		st->last_batch = last;
	}
	pthread_mutex_unlock(&st->lock);
	return result;
}

/* An UPDATE on one leased job, run at NORMAL durability (leases and progress are cheap to
 * lose: an expired lease re-queues the job, a lost progress value is refreshed). */
static int store_lease_update(store *st, int q, const char *id, const char *owner,
			      double value, int is_double)
{
	int result;
	pthread_mutex_lock(&st->lock);
	store_exec(st, Q_SYNC_NORMAL);
	sqlite3_stmt *s = st->q[q];
	store_bind_text(s, 1, id);
	store_bind_text(s, 2, owner);
	if (is_double)
		sqlite3_bind_double(s, 3, value);
	else
		sqlite3_bind_int64(s, 3, (long long)value);
	result = store_exec(st, q);
	if (result == STORE_OK && sqlite3_changes(st->db) == 0)
		result = STORE_ECONFLICT;
	store_exec(st, Q_SYNC_FULL);
	pthread_mutex_unlock(&st->lock);
	return result;
}

int store_job_renew(store *st, const char *id, const char *owner, int lease_s)
{
	return store_lease_update(st, Q_RENEW, id, owner,
				  (double)(store_now_ms() + (long long)lease_s * 1000), 0);
}

int store_job_progress(store *st, const char *id, const char *owner, double progress)
{
	if (!(progress >= 0))
		progress = 0;
	if (progress > 1)
		progress = 1;
	return store_lease_update(st, Q_PROGRESS, id, owner, progress, 1);
}

/* Ends one job inside the caller's transaction: STORE_ECONFLICT when the lease was lost
 * (nothing written for it). Under st->lock. */
static int store_finish_locked(store *st, const char *owner, const store_finish *f,
			       long long now)
{
	int result;
	sqlite3_stmt *s = st->q[Q_FINISH];
	store_bind_text(s, 1, f->id);
	store_bind_text(s, 2, owner);
	store_bind_text(s, 3, store_state_name(f->state));
	sqlite3_bind_int64(s, 4, now);
	store_bind_text(s, 5, f->state == JOB_SUCCEEDED ? NULL : f->error_code);
	store_bind_text(s, 6, f->state == JOB_SUCCEEDED ? NULL : f->error_message);
	if ((result = store_exec(st, Q_FINISH)) != STORE_OK)
		return result;
	if (sqlite3_changes(st->db) == 0)
		return STORE_ECONFLICT;
	if (f->state == JOB_SUCCEEDED) {
		s = st->q[Q_RESULT_INSERT];
		store_bind_text(s, 1, f->id);
		store_bind_text(s, 2, f->result_json ? f->result_json : "{}");
		store_bind_text(s, 3, f->headline_json);
		result = store_exec(st, Q_RESULT_INSERT);
	}
	return result;
}

int store_job_finish_many(store *st, const char *owner, store_finish *f, int n)
{
	int result = STORE_OK;
	int in_tx = 0;
	long long now = store_now_ms();
	size_t bytes = 0;
	if (n <= 0)
		return STORE_OK;
	for (int i = 0; i < n; i++)
		bytes += f[i].result_json ? strlen(f[i].result_json) : 0;
	pthread_mutex_lock(&st->lock);
	/* a large group starts on an empty WAL: should it not fit on the disk, the WAL then
	 * holds only its uncommitted frames, which the checkpoint below drops without writing */
	if (bytes > STORE_LARGE_TX_BYTES)
		store_exec(st, Q_CHECKPOINT);
	if ((result = store_exec(st, Q_BEGIN)) != STORE_OK)
		goto out;
	in_tx = 1;
	for (int i = 0; i < n; i++) {
		f[i].status = store_finish_locked(st, owner, &f[i], now);
		if (f[i].status != STORE_OK && f[i].status != STORE_ECONFLICT) {
			result = f[i].status;
			goto out;
		}
	}
	/* one durable commit (synchronous=FULL) for the whole group */
	result = store_exec(st, Q_COMMIT);
	in_tx = result != STORE_OK;
out:
	if (in_tx)
		store_exec(st, Q_ROLLBACK);
	/* and ends on one: a large result moves into the database file while there is room,
	 * and a failed group's frames are dropped */
	if (bytes > STORE_LARGE_TX_BYTES || result == STORE_ENOSPACE)
		store_exec(st, Q_CHECKPOINT);
	if (result != STORE_OK)
		for (int i = 0; i < n; i++)
			f[i].status = result;
	pthread_mutex_unlock(&st->lock);
	return result;
}

int store_job_finish(store *st, const char *id, const char *owner, int state,
		     const char *result_json, const char *headline_json, const char *error_code,
		     const char *error_message)
{
	store_finish f = {id, state, result_json, headline_json, error_code, error_message, 0};
	int result = store_job_finish_many(st, owner, &f, 1);
	return result == STORE_OK ? f.status : result;
}

int store_job_requeue(store *st, const char *id, const char *owner, int count_attempt)
{
	int result;
	pthread_mutex_lock(&st->lock);
	sqlite3_stmt *s = st->q[Q_REQUEUE];
	store_bind_text(s, 1, id);
	store_bind_text(s, 2, owner);
	sqlite3_bind_int(s, 3, count_attempt ? 1 : 0);
	result = store_exec(st, Q_REQUEUE);
	if (result == STORE_OK && sqlite3_changes(st->db) == 0)
		result = STORE_ECONFLICT;
	pthread_mutex_unlock(&st->lock);
	return result;
}

/* A count query with text parameters a (and b); -1 on error. Under lock. */
static long long store_count2(store *st, int q, const char *a, const char *b)
{
	long long n = -1;
	store_bind_text(st->q[q], 1, a);
	if (b)
		store_bind_text(st->q[q], 2, b);
	if (sqlite3_step(st->q[q]) == SQLITE_ROW)
		n = sqlite3_column_int64(st->q[q], 0);
	store_done(st, q);
	return n;
}

int store_job_cancel_owned(store *st, const char *id, const char *owner, int *prev_state,
			   int *cancelled)
{
	int result;
	int in_tx = 0;
	*prev_state = -1;
	*cancelled = 0;
	pthread_mutex_lock(&st->lock);
	if ((result = store_exec(st, Q_BEGIN)) != STORE_OK)
		goto out;
	in_tx = 1;
	sqlite3_stmt *s = st->q[Q_STATUS_OF];
	store_bind_text(s, 1, id);
	int rc = sqlite3_step(s);
	if (rc == SQLITE_ROW)
		*prev_state = store_state_parse((const char *)sqlite3_column_text(s, 0));
	store_done(st, Q_STATUS_OF);
	if (rc != SQLITE_ROW) {
		result = rc == SQLITE_DONE ? STORE_ENOTFOUND : STORE_EDB;
		goto out;
	}
	if (owner && store_count2(st, Q_OWNER_CHECK, id, owner) != 1) {
		result = STORE_ENOTFOUND; /* not this key's: as if there were no such job */
		*prev_state = -1;
		goto out;
	}
	if (store_state_final(*prev_state)) {
		result = STORE_ECONFLICT;
		goto out;
	}
	if (owner) {
		long long others = store_count2(st, Q_OWNER_OTHERS, id, owner);
		store_bind_text(st->q[Q_OWNER_DEL], 1, id);
		store_bind_text(st->q[Q_OWNER_DEL], 2, owner);
		if (others < 0 || (result = store_exec(st, Q_OWNER_DEL)) != STORE_OK) {
			result = others < 0 ? STORE_EDB : result;
			goto out;
		}
		if (others > 0) { /* another key still waits on it: it runs on for them */
			result = store_exec(st, Q_COMMIT);
			in_tx = result != STORE_OK;
			goto out;
		}
	}
	*cancelled = 1;
	s = st->q[Q_CANCEL];
	store_bind_text(s, 1, id);
	sqlite3_bind_int64(s, 2, store_now_ms());
	if ((result = store_exec(st, Q_CANCEL)) != STORE_OK)
		goto out;
	result = store_exec(st, Q_COMMIT);
	in_tx = result != STORE_OK;
out:
	if (in_tx)
		store_exec(st, Q_ROLLBACK);
	if (result != STORE_OK)
		*cancelled = 0;
	pthread_mutex_unlock(&st->lock);
	return result;
}

int store_requeue_expired(store *st, int max_attempts, int *requeued, int *failed)
{
	int result;
	int in_tx = 0;
	long long now = store_now_ms();
	pthread_mutex_lock(&st->lock);
	if ((result = store_exec(st, Q_BEGIN)) != STORE_OK)
		goto out;
	in_tx = 1;
	sqlite3_stmt *s = st->q[Q_EXPIRE_FAIL];
	sqlite3_bind_int64(s, 1, now);
	sqlite3_bind_int(s, 2, max_attempts);
	if ((result = store_exec(st, Q_EXPIRE_FAIL)) != STORE_OK)
		goto out;
	if (failed)
		*failed = sqlite3_changes(st->db);
	s = st->q[Q_EXPIRE_REQUEUE];
	sqlite3_bind_int64(s, 1, now);
	if ((result = store_exec(st, Q_EXPIRE_REQUEUE)) != STORE_OK)
		goto out;
	if (requeued)
		*requeued = sqlite3_changes(st->db);
	result = store_exec(st, Q_COMMIT);
	in_tx = result != STORE_OK;
out:
	if (in_tx)
		store_exec(st, Q_ROLLBACK);
	pthread_mutex_unlock(&st->lock);
	return result;
}

int store_requeue_orphans(store *st, const char *owner, int *requeued)
{
	pthread_mutex_lock(&st->lock);
	sqlite3_stmt *s = st->q[Q_ORPHANS];
	store_bind_text(s, 1, owner);
	int result = store_exec(st, Q_ORPHANS);
	if (requeued)
		*requeued = result == STORE_OK ? sqlite3_changes(st->db) : 0;
	pthread_mutex_unlock(&st->lock);
	return result;
}

int store_result_get(store *st, const char *id, char **json)
{
	int result;
	*json = NULL;
	pthread_mutex_lock(&st->lock);
	sqlite3_stmt *s = st->q[Q_RESULT_GET];
	store_bind_text(s, 1, id);
	int rc = sqlite3_step(s);
	if (rc == SQLITE_ROW) {
		*json = store_strdup_col(s, 0);
		result = *json ? STORE_OK : STORE_ENOMEM;
	} else {
		result = rc == SQLITE_DONE ? STORE_ENOTFOUND : STORE_EDB;
	}
	store_done(st, Q_RESULT_GET);
	pthread_mutex_unlock(&st->lock);
	return result;
}

int store_counts(store *st, long long counts[JOB_NSTATES])
{
	int result = STORE_OK;
	int rc;
	for (int i = 0; i < JOB_NSTATES; i++)
		counts[i] = 0;
	pthread_mutex_lock(&st->lock);
	sqlite3_stmt *s = st->q[Q_COUNTS];
	while ((rc = sqlite3_step(s)) == SQLITE_ROW) {
		int k = store_state_parse((const char *)sqlite3_column_text(s, 0));
		if (k >= 0)
			counts[k] = sqlite3_column_int64(s, 1);
	}
	if (rc != SQLITE_DONE)
		result = STORE_EDB;
	store_done(st, Q_COUNTS);
	pthread_mutex_unlock(&st->lock);
	return result;
}

/* ---- Batches ------------------------------------------------------------------------------ */

static long long store_count_locked(store *st, int q, int *ok)
{
	long long n = 0;
	*ok = sqlite3_step(st->q[q]) == SQLITE_ROW;
	if (*ok)
		n = sqlite3_column_int64(st->q[q], 0);
	store_done(st, q);
	return n;
}

int store_batch_submit_owned(store *st, const char *owner, const char *label,
			     const char *columns, const store_batch_case *cases, int n,
			     long long batch_queue_max, char id[40], int *n_new, int *n_cached)
{
	int result;
	int in_tx = 0, ok = 0;
	long long now = store_now_ms();
	store_job j;

	memset(&j, 0, sizeof j);
	*n_new = *n_cached = 0;
	id[0] = '\0';
	pthread_mutex_lock(&st->lock);
	if ((result = store_exec(st, Q_BEGIN)) != STORE_OK)
		goto out;
	in_tx = 1;
	long long queued = store_count_locked(st, Q_COUNT_QUEUED_BATCH, &ok);
	if (!ok) {
		result = STORE_EDB;
		goto out;
	}
	if ((result = store_random_id(id, 'b')) != STORE_OK)
		goto out;
	sqlite3_stmt *s = st->q[Q_BATCH_INSERT];
	store_bind_text(s, 1, id);
	store_bind_text(s, 2, label);
	store_bind_text(s, 3, columns);
	sqlite3_bind_int64(s, 4, now);
	sqlite3_bind_int(s, 5, n);
	if ((result = store_exec(st, Q_BATCH_INSERT)) != STORE_OK)
		goto out;
	long long bseq = sqlite3_last_insert_rowid(st->db);
	for (int i = 0; i < n; i++) {
		char jid[40];
		int cached = 0;
		result = store_find_key_locked(st, cases[i].cache_key, &j);
		if (result == STORE_OK) {
			snprintf(jid, sizeof jid, "%s", j.id);
			cached = 1;
			store_job_clear(&j);
			(*n_cached)++;
		} else if (result == STORE_ENOTFOUND) {
			if (queued + *n_new >= batch_queue_max) {
				result = STORE_EFULL;
				goto out;
			}
			if ((result = store_new_id(jid)) != STORE_OK)
				goto out;
			s = st->q[Q_INSERT];
			store_bind_text(s, 1, jid);
			store_bind_text(s, 2, cases[i].kind);
			store_bind_text(s, 3, cases[i].cache_key);
			store_bind_text(s, 4, cases[i].canonical);
			store_bind_text(s, 5, cases[i].label);
			sqlite3_bind_int64(s, 6, now);
			sqlite3_bind_int64(s, 7, bseq);
			sqlite3_bind_double(s, 8, cases[i].cost_s);
			if ((result = store_exec(st, Q_INSERT)) != STORE_OK)
				goto out;
			(*n_new)++;
		} else {
			goto out;
		}
		s = st->q[Q_BATCH_JOB_INSERT];
		sqlite3_bind_int64(s, 1, bseq);
		sqlite3_bind_int(s, 2, i);
		store_bind_text(s, 3, jid);
		sqlite3_bind_int(s, 4, cached);
		store_bind_text(s, 5, cases[i].inputs);
		if ((result = store_exec(st, Q_BATCH_JOB_INSERT)) != STORE_OK)
			goto out;
	}
	if (owner) { /* the batch's owner owns it and each of its cases' jobs */
		if ((result = store_owner_add_locked(st, id, owner)) != STORE_OK)
			goto out;
		s = st->q[Q_OWNER_ADD_BATCH];
		sqlite3_bind_int64(s, 1, bseq);
		store_bind_text(s, 2, owner);
		sqlite3_bind_int64(s, 3, now);
		if ((result = store_exec(st, Q_OWNER_ADD_BATCH)) != STORE_OK)
			goto out;
	}
	/* durable (synchronous=FULL) before the client hears of the batch */
	result = store_exec(st, Q_COMMIT);
	in_tx = result != STORE_OK;
out:
	if (in_tx)
		store_exec(st, Q_ROLLBACK);
	if (result == STORE_ENOSPACE)
		store_exec(st, Q_CHECKPOINT); /* a large batch that did not fit */
	if (result != STORE_OK) {
		id[0] = '\0';
		*n_new = *n_cached = 0;
	}
	pthread_mutex_unlock(&st->lock);
	return result;
}

static int store_batch_get_locked(store *st, const char *id, store_batch *b)
{
	int result;
	sqlite3_stmt *s = st->q[Q_BATCH_GET];
	memset(b, 0, sizeof *b);
	store_bind_text(s, 1, id);
	int rc = sqlite3_step(s);
	if (rc == SQLITE_ROW) {
		b->seq = sqlite3_column_int64(s, 0);
		store_copy_col(s, 1, b->id, sizeof b->id);
		b->label = store_strdup_col(s, 2);
		b->columns = store_strdup_col(s, 3);
		b->created_ms = sqlite3_column_int64(s, 4);
		b->n_cases = sqlite3_column_int(s, 5);
		result = STORE_OK;
	} else {
		result = rc == SQLITE_DONE ? STORE_ENOTFOUND : STORE_EDB;
	}
	store_done(st, Q_BATCH_GET);
	return result;
}

void store_batch_free(store_batch *b, store_batch_item *items, int n)
{
	if (b) {
		free(b->label);
		free(b->columns);
		memset(b, 0, sizeof *b);
	}
	for (int i = 0; items && i < n; i++) {
		free(items[i].inputs);
		free(items[i].label);
		free(items[i].headline);
		free(items[i].error_message);
	}
	free(items);
}

int store_batch_get(store *st, const char *id, store_batch *b, store_batch_item **items, int *n)
{
	int result;
	int count = 0;
	store_batch_item *v = NULL;
	*items = NULL;
	*n = 0;
	pthread_mutex_lock(&st->lock);
	if ((result = store_batch_get_locked(st, id, b)) != STORE_OK)
		goto out;
	v = calloc(b->n_cases > 0 ? (size_t)b->n_cases : 1, sizeof *v);
	if (!v) {
		result = STORE_ENOMEM;
		goto out;
	}
	sqlite3_stmt *s = st->q[Q_BATCH_ITEMS];
	sqlite3_bind_int64(s, 1, b->seq);
	int rc;
	while (count < b->n_cases && (rc = sqlite3_step(s)) == SQLITE_ROW) {
		store_batch_item *it = &v[count++];
		it->index = sqlite3_column_int(s, 0);
		store_copy_col(s, 1, it->job_id, sizeof it->job_id);
		it->cached = sqlite3_column_int(s, 2);
		it->inputs = store_strdup_col(s, 3);
		store_copy_col(s, 4, it->kind, sizeof it->kind);
		it->state = store_state_parse((const char *)sqlite3_column_text(s, 5));
		it->progress = sqlite3_column_double(s, 6);
		it->label = store_strdup_col(s, 7);
		store_copy_col(s, 8, it->error_code, sizeof it->error_code);
		it->error_message = store_strdup_col(s, 9);
		it->headline = store_strdup_col(s, 10);
	}
	store_done(st, Q_BATCH_ITEMS);
	if (count != b->n_cases)
		result = STORE_EDB;
out:
	pthread_mutex_unlock(&st->lock);
	if (result == STORE_OK) {
		*items = v;
		*n = count;
	} else {
		store_batch_free(b, v, count);
	}
	return result;
}

int store_batch_list(store *st, const char *owner, const char *before, int limit,
		     store_batch **out, int *n)
{
	int result = STORE_OK, count = 0, rc = SQLITE_DONE;
	store_batch *v = calloc(limit > 0 ? (size_t)limit : 1, sizeof *v);
	*out = NULL;
	*n = 0;
	if (!v)
		return STORE_ENOMEM;
	pthread_mutex_lock(&st->lock);
	sqlite3_stmt *s = st->q[Q_BATCH_LIST];
	store_bind_text(s, 1, before);
	store_bind_text(s, 2, owner);
	sqlite3_bind_int(s, 3, limit);
	while (count < limit && (rc = sqlite3_step(s)) == SQLITE_ROW) {
		store_batch *b = &v[count++];
		b->seq = sqlite3_column_int64(s, 0);
		store_copy_col(s, 1, b->id, sizeof b->id);
		b->label = store_strdup_col(s, 2);
		b->columns = store_strdup_col(s, 3);
		b->created_ms = sqlite3_column_int64(s, 4);
		b->n_cases = sqlite3_column_int(s, 5);
		b->n_ended = sqlite3_column_int(s, 6);
	}
	if (count < limit && rc != SQLITE_DONE)
		result = STORE_EDB;
	store_done(st, Q_BATCH_LIST);
	pthread_mutex_unlock(&st->lock);
	if (result == STORE_OK) {
		*out = v;
		*n = count;
	} else {
		store_batch_list_free(v, count);
	}
	return result;
}

int store_batch_cancel_owned(store *st, const char *id, const char *owner, int *cancelled)
{
	store_batch b;
	*cancelled = 0;
	pthread_mutex_lock(&st->lock);
	int result = store_batch_get_locked(st, id, &b);
	if (result == STORE_OK && owner && store_count2(st, Q_OWNER_CHECK, id, owner) != 1)
		result = STORE_ENOTFOUND;
	if (result == STORE_OK) {
		sqlite3_stmt *s = st->q[Q_BATCH_CANCEL];
		sqlite3_bind_int64(s, 1, b.seq);
		sqlite3_bind_int64(s, 2, store_now_ms());
		store_bind_text(s, 3, owner);
		result = store_exec(st, Q_BATCH_CANCEL);
		if (result == STORE_OK)
			*cancelled = sqlite3_changes(st->db);
	}
	pthread_mutex_unlock(&st->lock);
	store_batch_free(&b, NULL, 0);
	return result;
}

/* ---- API keys ------------------------------------------------------------------------------ */

int store_key_create(store *st, const char *id, const char *hash, const char *role,
		     const char *label, int rate_per_min, int max_active)
{
	pthread_mutex_lock(&st->lock);
	sqlite3_stmt *s = st->q[Q_KEY_INSERT];
	store_bind_text(s, 1, id);
	store_bind_text(s, 2, hash);
	store_bind_text(s, 3, role);
	store_bind_text(s, 4, label);
	sqlite3_bind_int(s, 5, rate_per_min);
	sqlite3_bind_int(s, 6, max_active);
	sqlite3_bind_int64(s, 7, store_now_ms());
	int result = store_exec(st, Q_KEY_INSERT);
	pthread_mutex_unlock(&st->lock);
	return result;
}

int store_key_revoke(store *st, const char *id)
{
	pthread_mutex_lock(&st->lock);
	sqlite3_stmt *s = st->q[Q_KEY_REVOKE];
	store_bind_text(s, 1, id);
	sqlite3_bind_int64(s, 2, store_now_ms());
	int result = store_exec(st, Q_KEY_REVOKE);
	if (result == STORE_OK && sqlite3_changes(st->db) == 0)
		result = STORE_ENOTFOUND;
	pthread_mutex_unlock(&st->lock);
	return result;
}

int store_key_lookup(store *st, const char *hash, store_key *out)
{
	int result;
	memset(out, 0, sizeof *out);
	pthread_mutex_lock(&st->lock);
	sqlite3_stmt *s = st->q[Q_KEY_LOOKUP];
	store_bind_text(s, 1, hash);
	int rc = sqlite3_step(s);
	if (rc == SQLITE_ROW) {
		store_copy_col(s, 0, out->id, sizeof out->id);
		store_copy_col(s, 1, out->role, sizeof out->role);
		out->rate_per_min = sqlite3_column_int(s, 2);
		out->max_active = sqlite3_column_int(s, 3);
		out->cost_budget = sqlite3_column_int64(s, 5);
		out->batch_cases_max = sqlite3_column_int64(s, 6);
		out->revoked_ms = sqlite3_column_int64(s, 4);
		result = STORE_OK;
	} else {
		result = rc == SQLITE_DONE ? STORE_ENOTFOUND : STORE_EDB;
	}
	store_done(st, Q_KEY_LOOKUP);
	pthread_mutex_unlock(&st->lock);
	return result;
}

int store_key_list(store *st, void (*each)(void *ctx, const store_key *k, const char *label,
					   long long created_ms), void *ctx)
{
	int rc;
	pthread_mutex_lock(&st->lock);
	sqlite3_stmt *s = st->q[Q_KEY_LIST];
	while ((rc = sqlite3_step(s)) == SQLITE_ROW) {
		store_key k;
		memset(&k, 0, sizeof k);
		store_copy_col(s, 0, k.id, sizeof k.id);
		store_copy_col(s, 1, k.role, sizeof k.role);
		k.rate_per_min = sqlite3_column_int(s, 3);
		k.max_active = sqlite3_column_int(s, 4);
		k.revoked_ms = sqlite3_column_int64(s, 6);
		k.cost_budget = sqlite3_column_int64(s, 7);
		k.batch_cases_max = sqlite3_column_int64(s, 8);
		each(ctx, &k, (const char *)sqlite3_column_text(s, 2), sqlite3_column_int64(s, 5));
	}
	store_done(st, Q_KEY_LIST);
	pthread_mutex_unlock(&st->lock);
	return rc == SQLITE_DONE ? STORE_OK : STORE_EDB;
}

int store_count_active_by(store *st, const char *key_id, long long *n)
{
	pthread_mutex_lock(&st->lock);
	sqlite3_stmt *s = st->q[Q_COUNT_ACTIVE_BY];
	store_bind_text(s, 1, key_id);
	int rc = sqlite3_step(s);
	*n = rc == SQLITE_ROW ? sqlite3_column_int64(s, 0) : 0;
	store_done(st, Q_COUNT_ACTIVE_BY);
	pthread_mutex_unlock(&st->lock);
	return rc == SQLITE_ROW ? STORE_OK : STORE_EDB;
}

int store_job_set_submitter(store *st, const char *job_id, const char *key_id)
{
	pthread_mutex_lock(&st->lock);
	sqlite3_stmt *s = st->q[Q_SET_SUBMITTER];
	store_bind_text(s, 1, job_id);
	store_bind_text(s, 2, key_id);
	int result = store_exec(st, Q_SET_SUBMITTER);
	pthread_mutex_unlock(&st->lock);
	return result;
}

int store_job_set_error_path(store *st, const char *job_id, const char *path)
{
	pthread_mutex_lock(&st->lock);
	sqlite3_stmt *s = st->q[Q_SET_ERROR_PATH];
	store_bind_text(s, 1, job_id);
	store_bind_text(s, 2, path && path[0] ? path : NULL);
	int result = store_exec(st, Q_SET_ERROR_PATH);
	pthread_mutex_unlock(&st->lock);
	return result;
}

/* ---- Backup and checks ------------------------------------------------------------------- */

/* ---- Tenancy and budgets -------------------------------------------------------------- */

int store_owner_add(store *st, const char *obj_id, const char *key_id)
{
	pthread_mutex_lock(&st->lock);
	int result = store_owner_add_locked(st, obj_id, key_id);
	pthread_mutex_unlock(&st->lock);
	return result;
}

int store_owner_check(store *st, const char *obj_id, const char *key_id)
{
	pthread_mutex_lock(&st->lock);
	long long n = store_count2(st, Q_OWNER_CHECK, obj_id, key_id);
	pthread_mutex_unlock(&st->lock);
	return n < 0 ? STORE_EDB : n > 0 ? STORE_OK : STORE_ENOTFOUND;
}

int store_key_usage(store *st, const char *key_id, double *cost_s, long long *batch_cases)
{
	int result = STORE_EDB;
	pthread_mutex_lock(&st->lock);
	sqlite3_stmt *s = st->q[Q_USAGE_COST];
	store_bind_text(s, 1, key_id);
	if (sqlite3_step(s) == SQLITE_ROW) {
		*cost_s = sqlite3_column_double(s, 0);
		result = STORE_OK;
	}
	store_done(st, Q_USAGE_COST);
	*batch_cases = result == STORE_OK ? store_count2(st, Q_USAGE_CASES, key_id, NULL) : 0;
	if (*batch_cases < 0) {
		*batch_cases = 0;
		result = STORE_EDB;
	}
	pthread_mutex_unlock(&st->lock);
	return result;
}

int store_key_set_budget(store *st, const char *key_id, long long cost_budget_s,
			 long long batch_cases_max)
{
	pthread_mutex_lock(&st->lock);
	sqlite3_stmt *s = st->q[Q_KEY_BUDGET];
	store_bind_text(s, 1, key_id);
	sqlite3_bind_int64(s, 2, cost_budget_s);
	sqlite3_bind_int64(s, 3, batch_cases_max);
	int result = store_exec(st, Q_KEY_BUDGET);
	if (result == STORE_OK && sqlite3_changes(st->db) == 0)
		result = STORE_ENOTFOUND;
	pthread_mutex_unlock(&st->lock);
	return result;
}

/* ---- Retention ------------------------------------------------------------------------ */

/* (page_count - freelist_count) * page_size into *bytes. Under lock. */
static int store_live_locked(store *st, long long *bytes)
{
	int result = STORE_EDB;
	if (sqlite3_step(st->q[Q_LIVE_BYTES]) == SQLITE_ROW) {
		*bytes = sqlite3_column_int64(st->q[Q_LIVE_BYTES], 0);
		result = STORE_OK;
	}
	store_done(st, Q_LIVE_BYTES);
	return result;
}

int store_live_bytes(store *st, long long *bytes)
{
	pthread_mutex_lock(&st->lock);
	int result = store_live_locked(st, bytes);
	pthread_mutex_unlock(&st->lock);
	return result;
}

int store_upload_referenced(store *st, const char *id)
{
	pthread_mutex_lock(&st->lock);
	store_bind_text(st->q[Q_UPLOAD_REF], 1, id);
	int rc = sqlite3_step(st->q[Q_UPLOAD_REF]);
	store_done(st, Q_UPLOAD_REF);
	pthread_mutex_unlock(&st->lock);
	return rc == SQLITE_ROW ? STORE_OK : rc == SQLITE_DONE ? STORE_ENOTFOUND : STORE_EDB;
}

/* Runs prune statement q (?1 = x when x >= 0); the rows it changed into *changes. */
static int store_prune_step(store *st, int q, long long x, long long *changes)
{
	if (x >= 0)
		sqlite3_bind_int64(st->q[q], 1, x);
	int result = store_exec(st, q);
	if (changes)
		*changes = result == STORE_OK ? sqlite3_changes(st->db) : 0;
	return result;
}

/* Calls o->each(what, id) for each id that query q lists; their count into *count. */
static int store_prune_list(store *st, int q, const store_prune_opts *o, const char *what,
			    long long *count)
{
	int rc;
	*count = 0;
	while ((rc = sqlite3_step(st->q[q])) == SQLITE_ROW) {
		(*count)++;
		if (o->each)
			o->each(o->ctx, what, (const char *)sqlite3_column_text(st->q[q], 0));
	}
	store_done(st, q);
	return rc == SQLITE_DONE ? STORE_OK : STORE_EDB;
}

/* Removes the jobs in prune_set (after unmarking every job of a batch that keeps one),
 * their results and owners, and the batches that lose all their jobs; *njobs: how many.
 * Under lock, in the prune's transaction. */
static int store_prune_marked(store *st, const store_prune_opts *o, store_prune_report *r,
			      long long *njobs)
{
	static const int del[] = {Q_PRUNE_DEL_BATCH_OWNERS, Q_PRUNE_DEL_RESULTS,
				  Q_PRUNE_DEL_OWNERS,       Q_PRUNE_DEL_BATCH_JOBS,
				  Q_PRUNE_DEL_BATCHES,      Q_PRUNE_DEL_JOBS,
				  Q_PRUNE_CLEAR};
	long long changed = 1, nb = 0;
	int result = STORE_OK;
	*njobs = 0;
	while (result == STORE_OK && changed > 0)
		result = store_prune_step(st, Q_PRUNE_KEEP, -1, &changed);
	if (result == STORE_OK)
		result = store_prune_list(st, Q_PRUNE_LIST_JOBS, o, "job", njobs);
	if (result == STORE_OK)
		result = store_prune_list(st, Q_PRUNE_LIST_BATCHES, o, "batch", &nb);
	for (size_t i = 0; result == STORE_OK && i < sizeof del / sizeof del[0]; i++)
		result = store_prune_step(st, del[i], -1, NULL);
	r->jobs += *njobs;
	r->batches += nb;
	return result;
}

/* The uploads made before the window that no job names: their owner records go. */
static int store_prune_uploads(store *st, const store_prune_opts *o, store_prune_report *r)
{
	int result = STORE_OK, rc;
	char (*ids)[65] = NULL;
	size_t n = 0, cap = 0;
	sqlite3_bind_int64(st->q[Q_PRUNE_LIST_UPLOADS], 1, o->uploads_before_ms);
	while ((rc = sqlite3_step(st->q[Q_PRUNE_LIST_UPLOADS])) == SQLITE_ROW) {
		if (n == cap) {
			void *p = realloc(ids, (cap = cap ? 2 * cap : 16) * sizeof *ids);
			if (!p) {
				result = STORE_ENOMEM;
				break;
			}
			ids = p;
		}
		store_copy_col(st->q[Q_PRUNE_LIST_UPLOADS], 0, ids[n++], sizeof ids[0]);
	}
	store_done(st, Q_PRUNE_LIST_UPLOADS);
	if (result == STORE_OK && rc != SQLITE_DONE)
		result = STORE_EDB;
	for (size_t i = 0; result == STORE_OK && i < n; i++) {
		store_bind_text(st->q[Q_PRUNE_DEL_UPLOAD], 1, ids[i]);
		result = store_exec(st, Q_PRUNE_DEL_UPLOAD);
		if (o->each)
			o->each(o->ctx, "upload", ids[i]);
		r->uploads++;
	}
	free(ids);
	return result;
}

/* Gives freed pages back to the file system: a database made before auto_vacuum was set is
 * converted once (VACUUM), then PRAGMA incremental_vacuum, then the WAL is truncated. */
static void store_prune_vacuum(store *st)
{
	sqlite3_stmt *s = NULL;
	int mode = -1;
	/* maintenance, not data: run once per prune, like the connection setup */
	if (sqlite3_prepare_v2(st->db, "PRAGMA auto_vacuum", -1, &s, NULL) == SQLITE_OK &&
	    sqlite3_step(s) == SQLITE_ROW)
		mode = sqlite3_column_int(s, 0);
	sqlite3_finalize(s);
	if (mode == 0)
		sqlite3_exec(st->db, "PRAGMA auto_vacuum=INCREMENTAL; VACUUM", NULL, NULL, NULL);
	while (sqlite3_step(st->q[Q_INCR_VACUUM]) == SQLITE_ROW)
		;
	store_done(st, Q_INCR_VACUUM);
	store_exec(st, Q_CHECKPOINT);
}

int store_prune(store *st, const store_prune_opts *o, store_prune_report *r)
{
	int result;
	int in_tx = 0;
	long long live = 0, n = 0, marked = 0;
	pthread_mutex_lock(&st->lock);
	if ((result = store_exec(st, Q_BEGIN)) != STORE_OK)
		goto out;
	in_tx = 1;
	if ((result = store_live_locked(st, &r->bytes_before)) != STORE_OK)
		goto out;
	if (o->older_than_ms > 0) {
		if ((result = store_prune_step(st, Q_PRUNE_AGE, o->older_than_ms, NULL)) != STORE_OK ||
		    (result = store_prune_marked(st, o, r, &n)) != STORE_OK)
			goto out;
	}
	/* over the byte cap: the oldest finished jobs, in groups that double (at most twice
	 * the jobs needed go; a whole batch may have to go at once), until under it or
	 * nothing more may go */
	for (long long group = 1; o->max_bytes > 0;) {
		if ((result = store_live_locked(st, &live)) != STORE_OK || live <= o->max_bytes)
			break;
		if ((result = store_prune_step(st, Q_PRUNE_OLDEST, group, &marked)) != STORE_OK ||
		    (result = store_prune_marked(st, o, r, &n)) != STORE_OK)
			break;
		if (n == 0 && marked < group)
			break; /* every finished job was offered: the rest is needed */
		if (group < STORE_PRUNE_GROUP_MAX)
			group *= 2;
	}
	if (result != STORE_OK)
		goto out;
	if (o->uploads_before_ms > 0 && (result = store_prune_uploads(st, o, r)) != STORE_OK)
		goto out;
	if ((result = store_live_locked(st, &r->bytes_after)) != STORE_OK)
		goto out;
	if (o->dry_run) {
		result = store_exec(st, Q_ROLLBACK);
		in_tx = 0;
		goto out;
	}
	result = store_exec(st, Q_COMMIT);
	in_tx = result != STORE_OK;
	if (result == STORE_OK && (r->jobs || r->batches || r->uploads))
		store_prune_vacuum(st);
out:
	if (in_tx)
		store_exec(st, Q_ROLLBACK);
	pthread_mutex_unlock(&st->lock);
	return result;
}

int store_backup(store *st, const char *path, char *err, size_t errlen)
{
	int result = STORE_EDB;
	sqlite3 *dst = NULL;
	sqlite3_backup *b = NULL;
	if (sqlite3_open_v2(path, &dst, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, NULL) !=
	    SQLITE_OK) {
		snprintf(err, errlen, "cannot create %s: %s", path,
			 dst ? sqlite3_errmsg(dst) : "out of memory");
		goto out;
	}
	pthread_mutex_lock(&st->lock);
	b = sqlite3_backup_init(dst, "main", st->db, "main");
	int rc = b ? SQLITE_OK : sqlite3_errcode(dst);
	/* online backup in one step: in WAL mode it is one read transaction, a consistent
	 * snapshot, while the server's connection keeps writing (readers never block writers) */
	if (b)
		rc = sqlite3_backup_step(b, -1);
	if (b)
		sqlite3_backup_finish(b);
	pthread_mutex_unlock(&st->lock);
	if (rc != SQLITE_DONE) {
		snprintf(err, errlen, "backup to %s failed: %s", path, sqlite3_errstr(rc));
		goto out;
	}
	result = STORE_OK;
out:
	if (dst)
		sqlite3_close(dst);
	return result;
}

int store_integrity(store *st, char *msg, size_t cap)
{
	sqlite3_stmt *s = NULL;
	int result = STORE_EDB;
	pthread_mutex_lock(&st->lock);
	if (sqlite3_prepare_v2(st->db, "PRAGMA integrity_check", -1, &s, NULL) == SQLITE_OK &&
	    sqlite3_step(s) == SQLITE_ROW) {
		const unsigned char *t = sqlite3_column_text(s, 0);
		snprintf(msg, cap, "%s", t ? (const char *)t : "?");
		result = t && strcmp((const char *)t, "ok") == 0 ? STORE_OK : STORE_EDB;
	} else {
		snprintf(msg, cap, "%s", sqlite3_errmsg(st->db));
	}
	sqlite3_finalize(s);
	pthread_mutex_unlock(&st->lock);
	return result;
}

int store_size(store *st, long long *bytes)
{
	int result = STORE_EDB;
	char wal[4096];
	struct stat sb;
	*bytes = 0;
	pthread_mutex_lock(&st->lock);
	if (sqlite3_step(st->q[Q_SIZE]) == SQLITE_ROW) {
		*bytes = sqlite3_column_int64(st->q[Q_SIZE], 0);
		result = STORE_OK;
	}
	store_done(st, Q_SIZE);
	const char *path = sqlite3_db_filename(st->db, "main");
	int n = path ? snprintf(wal, sizeof wal, "%s-wal", path) : -1;
	if (result == STORE_OK && n > 0 && (size_t)n < sizeof wal && stat(wal, &sb) == 0)
		*bytes += (long long)sb.st_size;
	pthread_mutex_unlock(&st->lock);
	return result;
}

int store_schema_version(void)
{
	return STORE_NMIGRATIONS;
}

/* The names are store_sqlite_* (store_backend.h); the shared-store calls are NULL. */
const store_ops store_sqlite_ops = {
	.name = "sqlite",
	.close = store_close,
	.job_submit = store_job_submit_owned,
	.job_find_by_key = store_job_find_by_key,
	.job_get = store_job_get,
	.job_list = store_job_list_owned,
	.job_claim = store_job_claim,
	.job_claim_many = store_job_claim_many,
	.job_renew = store_job_renew,
	.job_progress = store_job_progress,
	.job_finish = store_job_finish,
	.job_finish_many = store_job_finish_many,
	.job_set_error_path = store_job_set_error_path,
	.job_requeue = store_job_requeue,
	.job_cancel = store_job_cancel_owned,
	.requeue_expired = store_requeue_expired,
	.requeue_orphans = store_requeue_orphans,
	.result_get = store_result_get,
	.counts = store_counts,
	.batch_submit = store_batch_submit_owned,
	.batch_get = store_batch_get,
	.batch_cancel = store_batch_cancel_owned,
	.batch_list = store_batch_list,
	.owner_add = store_owner_add,
	.owner_check = store_owner_check,
	.key_usage = store_key_usage,
	.key_set_budget = store_key_set_budget,
	.prune = store_prune,
	.live_bytes = store_live_bytes,
	.upload_referenced = store_upload_referenced,
	.key_create = store_key_create,
	.key_revoke = store_key_revoke,
	.key_lookup = store_key_lookup,
	.key_list = store_key_list,
	.count_active_by = store_count_active_by,
	.job_set_submitter = store_job_set_submitter,
	.backup = store_backup,
	.integrity = store_integrity,
	.size = store_size,
};
