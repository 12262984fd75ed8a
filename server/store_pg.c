/* server/store_pg.c: the PostgreSQL backend of the job store (store.h), shared by any number
 * of drilldyn nodes: claims with FOR UPDATE SKIP LOCKED, leases on the database's clock,
 * the cache key under a unique index, LISTEN/NOTIFY for ended jobs, uploads in chunks.
 *
 * One connection per handle behind a mutex (as the SQLite backend), every data statement
 * prepared on it (pg_prepare_all, again after a reconnect). Adding a call: a Q_ row and its
 * SQL, then pg_exec (one statement) or pg_begin/pg_end around several. Times are the
 * database server's milliseconds (PG_NOW), so nodes with skewed clocks agree on leases. */
#include "store_backend.h"

#include "limits.h"

#ifndef STORE_HAVE_PG

int store_pg_open(const char *conninfo, store **out, char *err, size_t errlen)
{
	*out = NULL;
	snprintf(err, errlen, "this drilldyn was built without PostgreSQL support (libpq-dev was "
			      "missing at build time; run make deps and rebuild)");
	return STORE_EDB;
}

int store_pg_available(void)
{
	return 0;
}

#else

#include <libpq-fe.h>
#include <poll.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

/* The advisory lock key held while migrating ("drilldyn" in ASCII): two nodes starting at
 * once migrate once, the second waits and finds the schema current. */
#define PG_MIGRATE_LOCK 0x6472696c6c64796eLL
/* Seconds between reconnection attempts of a handle whose connection broke: each call
 * meanwhile answers STORE_EUNAVAILABLE at once (503 + Retry-After) instead of blocking. */
#define PG_RECONNECT_S 1.0
/* How long a libpq connect may take (s): an unreachable host must not hold a request. */
#define PG_CONNECT_TIMEOUT "5"
/* Poll period of the listener thread (ms): the latency of its stop and reconnection. */
#define PG_LISTEN_POLL_MS 250
/* Parameters of the widest statement. */
#define PG_MAXP 8
#define PG_CHANNEL "drilldyn_events"

#define PG_NOW "(extract(epoch from clock_timestamp()) * 1000)::bigint"
#define LIVE "('queued','running','succeeded')"
#define JOB_COLS                                                                             \
	"id, kind, cache_key, canonical, label, status, progress, attempts, created_at,"    \
	" started_at, finished_at, error_code, error_message, error_path"
#define JOB_COLS_LIST                                                                        \
	"id, kind, cache_key, NULL, label, status, progress, attempts, created_at,"         \
	" started_at, finished_at, error_code, error_message, error_path"
#define JOB_COLS_J                                                                           \
	"j.id, j.kind, j.cache_key, j.canonical, j.label, j.status, j.progress, j.attempts,"\
	" j.created_at, j.started_at, j.finished_at, j.error_code, j.error_message, j.error_path"

/* Migration i takes the schema from version i to i + 1 (table drilldyn_schema). The tables
 * mirror store_sqlite.c's, so the two backends answer alike. */
static const char *const pg_migrations[] = {
	"CREATE TABLE jobs ("
	" seq bigserial PRIMARY KEY,"
	" id text NOT NULL UNIQUE,"
	" kind text NOT NULL,"
	" cache_key text NOT NULL,"
	" canonical text NOT NULL,"
	" label text,"
	" status text NOT NULL,"
	" progress double precision NOT NULL DEFAULT 0,"
	" attempts integer NOT NULL DEFAULT 0,"
	" created_at bigint NOT NULL,"
	" started_at bigint,"
	" finished_at bigint,"
	" lease_owner text,"
	" lease_expires bigint,"
	" error_code text,"
	" error_message text,"
	" batch_seq bigint NOT NULL DEFAULT 0,"
	" submitted_by text);"
	"CREATE INDEX jobs_status ON jobs(status, seq);"
	"CREATE INDEX jobs_kind ON jobs(kind, seq);"
	"CREATE INDEX jobs_cache ON jobs(cache_key, seq);"
	"CREATE INDEX jobs_claim ON jobs(status, batch_seq, seq);"
	"CREATE INDEX jobs_submitter ON jobs(submitted_by, status);"
	/* one live job per request, across every node: the second of two simultaneous
	 * submissions conflicts here and answers with the first's job */
	"CREATE UNIQUE INDEX jobs_cache_live ON jobs(cache_key) WHERE status IN " LIVE ";"
	"CREATE TABLE results ("
	" job_id text PRIMARY KEY REFERENCES jobs(id),"
	" body text NOT NULL,"
	" headline text);"
	"CREATE TABLE batches ("
	" seq bigserial PRIMARY KEY,"
	" id text NOT NULL UNIQUE,"
	" label text,"
	" columns text,"
	" created_at bigint NOT NULL,"
	" n_cases integer NOT NULL);"
	"CREATE TABLE batch_jobs ("
	" batch_seq bigint NOT NULL REFERENCES batches(seq),"
	" idx integer NOT NULL,"
	" job_id text NOT NULL REFERENCES jobs(id),"
	" cached integer NOT NULL,"
	" inputs text,"
	" PRIMARY KEY (batch_seq, idx));"
	"CREATE TABLE api_keys ("
	" id text PRIMARY KEY,"
	" hash text NOT NULL UNIQUE,"
	" role text NOT NULL,"
	" label text,"
	" rate_per_min integer NOT NULL DEFAULT 0,"
	" max_active integer NOT NULL DEFAULT 0,"
	" created_at bigint NOT NULL,"
	" revoked_at bigint);",
	/* 2: what makes nodes independent of a shared disk and of each other's memory: uploads
	 * content-addressed in chunks, and each key's token bucket */
	"CREATE TABLE uploads ("
	" id text PRIMARY KEY,"
	" size bigint NOT NULL,"
	" created_at bigint NOT NULL);"
	"CREATE TABLE upload_chunks ("
	" upload_id text NOT NULL REFERENCES uploads(id) ON DELETE CASCADE,"
	" idx integer NOT NULL,"
	" data bytea NOT NULL,"
	" PRIMARY KEY (upload_id, idx));"
	"CREATE TABLE rate_buckets ("
	" key_id text PRIMARY KEY,"
	" tokens double precision NOT NULL,"
	" t_ms bigint NOT NULL);",
	/* 3: the request field a failed job's error names (error.path), NULL when none (the
	 * SQLite backend's migration 4) */
	"ALTER TABLE jobs ADD COLUMN error_path text;",
	/* 4: the turn of the fair order, shared by every node (Q_CLAIM): which side (interactive
	 * or batch) is next, and the batch served last (round-robin among batches) */
	"CREATE TABLE claim_turn ("
	" id integer PRIMARY KEY CHECK (id = 1),"
	" batch_next integer NOT NULL,"
	" last_batch bigint NOT NULL);"
	"INSERT INTO claim_turn VALUES (1, 0, 0);",
	/* 5: tenancy, budgets, retention (issue 19; the SQLite backend's migration 5): the
	 * owners relation (jobs, batches, uploads), a job's estimated cost, the keys' own
	 * budgets, the prune's working set */
	"CREATE TABLE owners ("
	" obj_id text NOT NULL,"
	" key_id text NOT NULL,"
	" created_at bigint NOT NULL,"
	" PRIMARY KEY (obj_id, key_id));"
	"CREATE INDEX owners_key ON owners(key_id, obj_id);"
	"INSERT INTO owners (obj_id, key_id, created_at)"
	" SELECT id, submitted_by, created_at FROM jobs WHERE submitted_by IS NOT NULL;"
	"ALTER TABLE jobs ADD COLUMN cost_s double precision NOT NULL DEFAULT 0;"
	"ALTER TABLE api_keys ADD COLUMN cost_budget bigint NOT NULL DEFAULT 0;"
	"ALTER TABLE api_keys ADD COLUMN batch_cases_max bigint NOT NULL DEFAULT 0;"
	"CREATE INDEX jobs_finished ON jobs(finished_at);"
	"CREATE INDEX batch_jobs_job ON batch_jobs(job_id);"
	"CREATE TABLE prune_set (job_id text PRIMARY KEY);",
};
#define PG_NMIGRATIONS ((int)(sizeof pg_migrations / sizeof pg_migrations[0]))

enum {
	Q_FIND_KEY,
	Q_COUNT_QUEUED,
	Q_COUNT_QUEUED_BATCH,
	Q_PROMOTE,
	Q_INSERT,
	Q_CLAIM,
	Q_GET,
	Q_LIST,
	Q_SEQ_OF,
	Q_RENEW,
	Q_PROGRESS,
	Q_FINISH,
	Q_RESULT_INSERT,
	Q_REQUEUE,
	Q_STATUS_OF,
	Q_CANCEL,
	Q_EXPIRE_FAIL,
	Q_EXPIRE_REQUEUE,
	Q_RESULT_GET,
	Q_COUNTS,
	Q_NOTIFY,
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
	Q_UPLOAD_EXISTS,
	Q_RATE_INIT,
	Q_RATE_GET,
	Q_RATE_SET,
	Q_CHECK_RESULTS,
	Q_CHECK_UPLOADS,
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
	Q_PRUNE_LOCK,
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
	Q_PRUNE_DEL_UPLOAD_OWNERS,
	Q_PRUNE_DEL_UPLOAD,
	Q_N
};

/* A finished job no live batch (one with a queued or running job) needs: prunable. */
#define PRUNE_FREE                                                                           \
	"status IN ('succeeded','failed','cancelled') AND NOT EXISTS (SELECT 1 FROM batch_jobs" \
	" bj JOIN batch_jobs b2 ON b2.batch_seq = bj.batch_seq JOIN jobs j2 ON j2.id = b2.job_id" \
	" WHERE bj.job_id = jobs.id AND j2.status IN ('queued','running'))"
/* The advisory lock a prune holds ("prune" in ASCII): nodes prune one at a time. */
#define PG_PRUNE_LOCK "465403966821"

static const char *const pg_sql[Q_N] = {
	[Q_FIND_KEY] = "SELECT " JOB_COLS " FROM jobs WHERE cache_key = $1 AND status IN " LIVE
		       " ORDER BY seq DESC LIMIT 1",
	[Q_COUNT_QUEUED] = "SELECT count(*) FROM jobs WHERE status = 'queued' AND batch_seq = 0",
	[Q_COUNT_QUEUED_BATCH] = "SELECT count(*) FROM jobs WHERE status = 'queued' AND batch_seq > 0",
	[Q_PROMOTE] = "UPDATE jobs SET batch_seq = 0 WHERE id = $1 AND status = 'queued'",
	/* a node that loses the race on the cache key inserts nothing and reads the winner */
	[Q_INSERT] = "INSERT INTO jobs (id, kind, cache_key, canonical, label, status, progress,"
		     " attempts, created_at, batch_seq, cost_s) VALUES ($1, $2, $3, $4, $5, 'queued',"
		     " 0, 0, " PG_NOW ", $6, $7) ON CONFLICT (cache_key) WHERE status IN " LIVE
		     " DO NOTHING RETURNING " JOB_COLS,
	/* The claim of up to $3 jobs in the fair order of $3 successive single claims (store.h),
	 * as one statement: interactive jobs (rank i, oldest first) and batch jobs (rank k in
	 * round-robin order: each batch's r-th case before any (r+1)-th, the batches after the
	 * one served last first) take turns, so a job's place in the order is 2i - (1 - b) or
	 * 2k - b (b = 1: the batch side's turn first). The turn (b, the batch served last) is
	 * the row of claim_turn, locked for the statement and advanced past the last job
	 * claimed, so the order is one across all nodes, not one per node; claims by nodes at
	 * the same moment queue on that row for the few ms a claim takes. Only the first $3
	 * of each side can be claimed; the jobs are locked FOR UPDATE SKIP LOCKED (another
	 * node's claim skips them instead of waiting) and leased in the same statement. */
	[Q_CLAIM] =
		"WITH t AS (SELECT batch_next, last_batch FROM claim_turn WHERE id = 1 FOR UPDATE),"
		" q AS (SELECT seq, batch_seq, row_number() OVER (PARTITION BY batch_seq"
		" ORDER BY seq) AS r FROM jobs WHERE status = 'queued'),"
		" o AS (SELECT seq, CASE WHEN batch_seq = 0 THEN 2 * r - (1 - t.batch_next) ELSE 2 *"
		" row_number() OVER (PARTITION BY batch_seq = 0 ORDER BY r, batch_seq <= t.last_batch,"
		" batch_seq) - t.batch_next END AS k FROM q, t WHERE r <= $3::int),"
		" c AS (SELECT j.seq, o.k FROM jobs j JOIN o ON o.seq = j.seq"
		" WHERE j.status = 'queued' ORDER BY o.k LIMIT $3::int FOR UPDATE OF j SKIP LOCKED),"
		" u AS (UPDATE jobs j SET status = 'running', lease_owner = $1,"
		" lease_expires = " PG_NOW " + $2::bigint * 1000, attempts = j.attempts + 1,"
		" started_at = " PG_NOW ", progress = 0 FROM c WHERE j.seq = c.seq"
		" RETURNING " JOB_COLS_J ", j.batch_seq, c.k),"
		/* the other side's turn after the last job claimed; its batch if it was one */
		" n AS (UPDATE claim_turn SET batch_next = CASE WHEN (SELECT batch_seq FROM u"
		" ORDER BY k DESC LIMIT 1) = 0 THEN 1 ELSE 0 END, last_batch = coalesce((SELECT"
		" batch_seq FROM u WHERE batch_seq > 0 ORDER BY k DESC LIMIT 1), last_batch)"
		" WHERE id = 1 AND EXISTS (SELECT 1 FROM u))"
		" SELECT * FROM u ORDER BY k",
	[Q_GET] = "SELECT " JOB_COLS " FROM jobs WHERE id = $1",
	[Q_LIST] = "SELECT " JOB_COLS_LIST " FROM jobs WHERE ($1::text IS NULL OR kind = $1)"
		   " AND ($2::text IS NULL OR status = $2) AND ($3::bigint IS NULL OR seq < $3)"
		   " AND ($5::text IS NULL OR EXISTS (SELECT 1 FROM owners o WHERE"
		   " o.obj_id = jobs.id AND o.key_id = $5)) ORDER BY seq DESC LIMIT $4",
	[Q_SEQ_OF] = "SELECT seq FROM jobs WHERE id = $1",
	[Q_RENEW] = "UPDATE jobs SET lease_expires = " PG_NOW " + $3::bigint * 1000"
		    " WHERE id = $1 AND lease_owner = $2 AND status = 'running'",
	[Q_PROGRESS] = "UPDATE jobs SET progress = $3 WHERE id = $1 AND lease_owner = $2"
		       " AND status = 'running'",
	[Q_FINISH] = "UPDATE jobs SET status = $3, progress = CASE WHEN $3 = 'succeeded' THEN 1"
		     " ELSE progress END, finished_at = " PG_NOW ", lease_owner = NULL,"
		     " lease_expires = NULL, error_code = $4, error_message = $5"
		     " WHERE id = $1 AND lease_owner = $2 AND status = 'running'",
	[Q_RESULT_INSERT] = "INSERT INTO results (job_id, body, headline) VALUES ($1, $2, $3)"
			    " ON CONFLICT (job_id) DO UPDATE SET body = $2, headline = $3",
	[Q_REQUEUE] = "UPDATE jobs SET status = 'queued', lease_owner = NULL, lease_expires = NULL,"
		      " started_at = NULL, progress = 0, attempts = CASE WHEN $3 = 0 AND"
		      " attempts > 0 THEN attempts - 1 ELSE attempts END"
		      " WHERE id = $1 AND lease_owner = $2 AND status = 'running'",
	[Q_STATUS_OF] = "SELECT status FROM jobs WHERE id = $1 FOR UPDATE",
	[Q_CANCEL] = "UPDATE jobs SET status = 'cancelled', finished_at = " PG_NOW ","
		     " lease_owner = NULL, lease_expires = NULL, error_code = 'cancelled',"
		     " error_message = 'cancelled by request'"
		     " WHERE id = $1 AND status IN ('queued','running')",
	[Q_EXPIRE_FAIL] = "UPDATE jobs SET status = 'failed', finished_at = " PG_NOW ","
			  " lease_owner = NULL, lease_expires = NULL, error_code = 'worker_lost',"
			  " error_message = 'the worker running this job was lost ' ||"
			  " attempts || ' times (lease expired)'"
			  " WHERE status = 'running' AND lease_expires < " PG_NOW
			  " AND attempts >= $1 RETURNING id",
	[Q_EXPIRE_REQUEUE] = "UPDATE jobs SET status = 'queued', lease_owner = NULL,"
			     " lease_expires = NULL, started_at = NULL, progress = 0"
			     " WHERE status = 'running' AND lease_expires < " PG_NOW,
	[Q_RESULT_GET] = "SELECT body FROM results WHERE job_id = $1",
	[Q_COUNTS] = "SELECT status, count(*) FROM jobs GROUP BY status",
	/* delivered at commit, to every node's listener (this one's too) */
	[Q_NOTIFY] = "SELECT pg_notify('" PG_CHANNEL "', $1)",
	[Q_BATCH_INSERT] = "INSERT INTO batches (id, label, columns, created_at, n_cases)"
			   " VALUES ($1, $2, $3, " PG_NOW ", $4) RETURNING seq",
	[Q_BATCH_JOB_INSERT] = "INSERT INTO batch_jobs (batch_seq, idx, job_id, cached, inputs)"
			       " VALUES ($1, $2, $3, $4, $5)",
	[Q_BATCH_GET] = "SELECT seq, id, label, columns, created_at, n_cases FROM batches"
			" WHERE id = $1",
	[Q_BATCH_LIST] = "SELECT b.seq, b.id, b.label, b.columns, b.created_at, b.n_cases,"
			 " (SELECT count(*) FROM batch_jobs bj JOIN jobs j ON j.id = bj.job_id"
			 " WHERE bj.batch_seq = b.seq AND j.status IN ('succeeded','failed','cancelled'))"
			 " FROM batches b WHERE ($1::text IS NULL OR b.seq < (SELECT seq FROM batches WHERE"
			 " id = $1)) AND ($2::text IS NULL OR EXISTS (SELECT 1 FROM owners o WHERE"
			 " o.obj_id = b.id AND o.key_id = $2)) ORDER BY b.seq DESC LIMIT $3",
	[Q_BATCH_ITEMS] = "SELECT b.idx, b.job_id, b.cached, b.inputs, j.kind, j.status,"
			  " j.progress, j.label, j.error_code, j.error_message, r.headline"
			  " FROM batch_jobs b JOIN jobs j ON j.id = b.job_id"
			  " LEFT JOIN results r ON r.job_id = b.job_id"
			  " WHERE b.batch_seq = $1 ORDER BY b.idx",
	[Q_BATCH_CANCEL] = "UPDATE jobs SET status = 'cancelled', finished_at = " PG_NOW ","
			   " lease_owner = NULL, lease_expires = NULL, error_code = 'cancelled',"
			   " error_message = 'cancelled with its batch'"
			   " WHERE status = 'queued' AND id IN"
			   " (SELECT job_id FROM batch_jobs WHERE batch_seq = $1)"
			   " AND ($2::text IS NULL OR NOT EXISTS (SELECT 1 FROM owners o"
			   " WHERE o.obj_id = jobs.id AND o.key_id <> $2)) RETURNING id",
	[Q_KEY_INSERT] = "INSERT INTO api_keys (id, hash, role, label, rate_per_min, max_active,"
			 " created_at) VALUES ($1, $2, $3, $4, $5, $6, " PG_NOW ")",
	[Q_KEY_REVOKE] = "UPDATE api_keys SET revoked_at = " PG_NOW
			 " WHERE id = $1 AND revoked_at IS NULL",
	[Q_KEY_LOOKUP] = "SELECT id, role, rate_per_min, max_active, revoked_at, cost_budget,"
			 " batch_cases_max FROM api_keys WHERE hash = $1",
	[Q_KEY_LIST] = "SELECT id, role, label, rate_per_min, max_active, created_at, revoked_at,"
		       " cost_budget, batch_cases_max FROM api_keys ORDER BY created_at, id",
	[Q_COUNT_ACTIVE_BY] = "SELECT count(*) FROM jobs WHERE submitted_by = $1 AND"
			      " status IN ('queued','running')",
	[Q_SET_SUBMITTER] = "UPDATE jobs SET submitted_by = $2 WHERE id = $1 AND submitted_by IS NULL",
	[Q_SET_ERROR_PATH] = "UPDATE jobs SET error_path = $2 WHERE id = $1",
	[Q_UPLOAD_EXISTS] = "SELECT 1 FROM uploads WHERE id = $1",
	/* a key's bucket starts full; the row lock serialises one key's requests on all nodes */
	[Q_RATE_INIT] = "INSERT INTO rate_buckets (key_id, tokens, t_ms) VALUES ($1, $2, " PG_NOW ")"
			" ON CONFLICT (key_id) DO NOTHING",
	[Q_RATE_GET] = "SELECT least($2::float8, tokens + (" PG_NOW " - t_ms) * $2::float8 / 60000.0),"
		       " " PG_NOW " FROM rate_buckets WHERE key_id = $1 FOR UPDATE",
	[Q_RATE_SET] = "UPDATE rate_buckets SET tokens = $2, t_ms = $3 WHERE key_id = $1",
	[Q_CHECK_RESULTS] = "SELECT count(*) FROM jobs j WHERE j.status = 'succeeded' AND NOT EXISTS"
			    " (SELECT 1 FROM results r WHERE r.job_id = j.id)",
	[Q_CHECK_UPLOADS] = "SELECT count(*) FROM uploads u WHERE u.size <> (SELECT"
			    " coalesce(sum(length(c.data)), 0) FROM upload_chunks c"
			    " WHERE c.upload_id = u.id)",
	[Q_SIZE] = "SELECT pg_database_size(current_database())",
	[Q_OWNER_ADD] = "INSERT INTO owners (obj_id, key_id, created_at) VALUES ($1, $2, " PG_NOW ")"
			" ON CONFLICT DO NOTHING",
	[Q_OWNER_CHECK] = "SELECT count(*) FROM owners WHERE obj_id = $1 AND key_id = $2",
	[Q_OWNER_OTHERS] = "SELECT count(*) FROM owners WHERE obj_id = $1 AND key_id <> $2",
	[Q_OWNER_DEL] = "DELETE FROM owners WHERE obj_id = $1 AND key_id = $2",
	[Q_OWNER_ADD_BATCH] = "INSERT INTO owners (obj_id, key_id, created_at) SELECT DISTINCT"
			      " job_id, $2, " PG_NOW " FROM batch_jobs WHERE batch_seq = $1"
			      " ON CONFLICT DO NOTHING",
	[Q_USAGE_COST] = "SELECT coalesce(sum(j.cost_s), 0) FROM owners o JOIN jobs j ON"
			 " j.id = o.obj_id WHERE o.key_id = $1 AND j.status IN ('queued','running')",
	[Q_USAGE_CASES] = "SELECT count(*) FROM owners o JOIN batches b ON b.id = o.obj_id"
			  " JOIN batch_jobs bj ON bj.batch_seq = b.seq JOIN jobs j ON j.id = bj.job_id"
			  " WHERE o.key_id = $1 AND j.status IN ('queued','running')",
	[Q_KEY_BUDGET] = "UPDATE api_keys SET cost_budget = $2, batch_cases_max = $3 WHERE id = $1",
	/* what retain_max_bytes bounds: the bytes of the results, requests and uploads (the
	 * database's own size only falls after a VACUUM FULL) */
	[Q_LIVE_BYTES] = "SELECT (SELECT coalesce(sum(octet_length(body) + coalesce(octet_length("
			 "headline), 0)), 0) FROM results) + (SELECT coalesce(sum(octet_length("
			 "canonical)), 0) FROM jobs) + (SELECT coalesce(sum(size), 0) FROM uploads)",
	[Q_UPLOAD_REF] = "SELECT count(*) FROM (SELECT 1 FROM jobs WHERE strpos(canonical, $1) > 0"
			 " LIMIT 1) x",
	[Q_PRUNE_LOCK] = "SELECT pg_advisory_xact_lock(" PG_PRUNE_LOCK ")",
	/* as in the SQLite backend: prune_set holds the jobs going; Q_PRUNE_KEEP, run until it
	 * changes nothing, keeps every job of a batch that keeps one */
	[Q_PRUNE_AGE] = "INSERT INTO prune_set (job_id) SELECT id FROM jobs WHERE finished_at < $1"
			" AND " PRUNE_FREE " ON CONFLICT DO NOTHING",
	[Q_PRUNE_OLDEST] = "INSERT INTO prune_set (job_id) SELECT id FROM jobs WHERE " PRUNE_FREE
			   " ORDER BY finished_at, seq LIMIT $1 ON CONFLICT DO NOTHING",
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
	/* an upload: its stored bytes (uploads) and its owners' records, by its newest date */
	[Q_PRUNE_LIST_UPLOADS] = "SELECT u.id FROM (SELECT obj_id AS id, created_at FROM owners"
				 " WHERE length(obj_id) = 64 UNION ALL SELECT id, created_at FROM"
				 " uploads) u GROUP BY u.id HAVING max(u.created_at) < $1 AND NOT"
				 " EXISTS (SELECT 1 FROM jobs WHERE strpos(jobs.canonical, u.id) > 0)",
	[Q_PRUNE_DEL_UPLOAD_OWNERS] = "DELETE FROM owners WHERE obj_id = $1",
	[Q_PRUNE_DEL_UPLOAD] = "DELETE FROM uploads WHERE id = $1",
};

struct store {
	const store_ops *ops; /* first: all that store.c reads */
	PGconn *conn;
	pthread_mutex_t lock;
	char *conninfo;
	double retry_at; /* CLOCK_MONOTONIC s before which a broken connection is not retried */
	int in_tx;       /* pg_begin succeeded and pg_end has not run yet */
	/* the listener: its own connection, LISTENing on PG_CHANNEL */
	void (*on_event)(void *ctx, int event, const char *job_id);
	void *event_ctx;
	pthread_t listener;
	int listener_started;
	atomic_int stop;
};

/* Text parameters of one statement; numbers are formatted into the struct. NULL: SQL NULL. */
typedef struct {
	const char *v[PG_MAXP];
	char num[PG_MAXP][32];
	int n;
} pg_args;

static void pa_s(pg_args *a, const char *s)
{
	a->v[a->n++] = s;
}

static void pa_ll(pg_args *a, long long x)
{
	snprintf(a->num[a->n], sizeof a->num[a->n], "%lld", x);
	a->v[a->n] = a->num[a->n];
	a->n++;
}

static void pa_d(pg_args *a, double x)
{
	snprintf(a->num[a->n], sizeof a->num[a->n], "%.17g", x);
	a->v[a->n] = a->num[a->n];
	a->n++;
}

static double pg_mono(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

static const char *pg_val(const PGresult *r, int row, int col)
{
	return PQgetisnull(r, row, col) ? NULL : PQgetvalue(r, row, col);
}

static long long pg_ll(const PGresult *r, int row, int col)
{
	const char *t = pg_val(r, row, col);
	return t ? strtoll(t, NULL, 10) : 0;
}

static char *pg_dup(const PGresult *r, int row, int col, int *oom)
{
	const char *t = pg_val(r, row, col);
	char *d = t ? strdup(t) : NULL;
	if (t && !d)
		*oom = 1;
	return d;
}

static void pg_copy(const PGresult *r, int row, int col, char *dst, size_t cap)
{
	const char *t = pg_val(r, row, col);
	snprintf(dst, cap, "%s", t ? t : "");
}

/* Reads a row of JOB_COLS into *j (cleared first). */
static int pg_row_job(const PGresult *r, int row, store_job *j)
{
	int oom = 0;
	memset(j, 0, sizeof *j);
	pg_copy(r, row, 0, j->id, sizeof j->id);
	pg_copy(r, row, 1, j->kind, sizeof j->kind);
	pg_copy(r, row, 2, j->cache_key, sizeof j->cache_key);
	j->canonical = pg_dup(r, row, 3, &oom);
	j->label = pg_dup(r, row, 4, &oom);
	j->state = store_state_parse(pg_val(r, row, 5));
	j->progress = pg_val(r, row, 6) ? strtod(pg_val(r, row, 6), NULL) : 0;
	j->attempts = (int)pg_ll(r, row, 7);
	j->created_ms = pg_ll(r, row, 8);
	j->started_ms = pg_ll(r, row, 9);
	j->finished_ms = pg_ll(r, row, 10);
	pg_copy(r, row, 11, j->error_code, sizeof j->error_code);
	j->error_message = pg_dup(r, row, 12, &oom);
	pg_copy(r, row, 13, j->error_path, sizeof j->error_path);
	if (oom) {
		store_job_clear(j);
		return STORE_ENOMEM;
	}
	return STORE_OK;
}

/* The store status of a failed result (or of no result at all). */
static int pg_status_of(PGconn *c, const PGresult *r)
{
	const char *state = r ? PQresultErrorField(r, PG_DIAG_SQLSTATE) : NULL;
	if (!c || PQstatus(c) != CONNECTION_OK)
		return STORE_EUNAVAILABLE;
	if (state && strcmp(state, "23505") == 0)
		return STORE_ECONFLICT; /* unique violation */
	if (state && (strcmp(state, "53100") == 0 || strcmp(state, "53200") == 0))
		return state[3] == '1' ? STORE_ENOSPACE : STORE_ENOMEM;
	/* 08: connection exception; 57P: admin shutdown, crash shutdown, cannot connect now */
	if (state && (strncmp(state, "08", 2) == 0 || strncmp(state, "57P", 3) == 0))
		return STORE_EUNAVAILABLE;
	return STORE_EDB;
}

static int pg_prepare_all(PGconn *c)
{
	char name[16];
	for (int i = 0; i < Q_N; i++) {
		snprintf(name, sizeof name, "q%d", i);
		PGresult *r = PQprepare(c, name, pg_sql[i], 0, NULL);
		int ok = r && PQresultStatus(r) == PGRES_COMMAND_OK;
		if (!ok)
			fprintf(stderr, "drilldyn: store_pg: cannot prepare q%d: %s", i,
				PQerrorMessage(c));
		PQclear(r);
		if (!ok)
			return STORE_EDB;
	}
	return STORE_OK;
}

/* A new connection; NULL with err filled. Quiet notices (CREATE ... IF NOT EXISTS). */
static void pg_quiet(void *arg, const char *msg)
{
	(void)arg;
	(void)msg;
}

static PGconn *pg_connect(const char *conninfo, char *err, size_t errlen)
{
	const char *keys[] = {"dbname", "connect_timeout", "application_name", NULL};
	const char *vals[] = {conninfo, PG_CONNECT_TIMEOUT, "drilldyn", NULL};
	/* expand_dbname: the URI's own parameters win over these defaults */
	PGconn *c = PQconnectdbParams(keys, vals, 1);
	if (!c || PQstatus(c) != CONNECTION_OK) {
		snprintf(err, errlen, "cannot connect to PostgreSQL: %s",
			 c ? PQerrorMessage(c) : "out of memory");
		PQfinish(c);
		return NULL;
	}
	PQsetNoticeProcessor(c, pg_quiet, NULL);
	return c;
}

/* The handle's connection, reconnected (and re-prepared) when it broke, at most once per
 * PG_RECONNECT_S. STORE_OK or STORE_EUNAVAILABLE. Under st->lock. */
static int pg_ensure(store *st)
{
	char err[256];
	if (st->conn && PQstatus(st->conn) == CONNECTION_OK)
		return STORE_OK;
	double now = pg_mono();
	if (now < st->retry_at)
		return STORE_EUNAVAILABLE;
	st->retry_at = now + PG_RECONNECT_S;
	PQfinish(st->conn);
	st->conn = pg_connect(st->conninfo, err, sizeof err);
	if (st->conn && pg_prepare_all(st->conn) != STORE_OK) {
		PQfinish(st->conn);
		st->conn = NULL;
	}
	return st->conn ? STORE_OK : STORE_EUNAVAILABLE;
}

/* Runs prepared statement q with args; *res (when given) receives the result to PQclear,
 * else it is cleared here. Under st->lock. */
static int pg_exec(store *st, int q, const pg_args *a, PGresult **res)
{
	int result;
	char name[16];
	PGresult *r = NULL;
	if (res)
		*res = NULL;
	if ((result = pg_ensure(st)) != STORE_OK)
		goto out;
	snprintf(name, sizeof name, "q%d", q);
	r = PQexecPrepared(st->conn, name, a ? a->n : 0, a ? a->v : NULL, NULL, NULL, 0);
	ExecStatusType s = r ? PQresultStatus(r) : PGRES_FATAL_ERROR;
	result = s == PGRES_COMMAND_OK || s == PGRES_TUPLES_OK ? STORE_OK : pg_status_of(st->conn, r);
	if (result == STORE_OK && res) {
		*res = r;
		r = NULL;
	}
out:
	PQclear(r);
	return result;
}

/* Transaction control (not data): BEGIN, and COMMIT when result is STORE_OK, ROLLBACK
 * otherwise; pg_end returns the final status. Under st->lock. */
static int pg_simple(PGconn *c, const char *sql)
{
	PGresult *r = PQexec(c, sql);
	int result = r && PQresultStatus(r) == PGRES_COMMAND_OK ? STORE_OK : pg_status_of(c, r);
	PQclear(r);
	return result;
}

static int pg_begin(store *st)
{
	int result = pg_ensure(st);
	if (result == STORE_OK)
		result = pg_simple(st->conn, "BEGIN");
	st->in_tx = result == STORE_OK;
	return result;
}

/* Ends what pg_begin began (nothing when it failed): the status after the commit. */
static int pg_end(store *st, int result)
{
	if (!st->in_tx)
		return result;
	st->in_tx = 0;
	if (result == STORE_OK)
		return pg_simple(st->conn, "COMMIT");
	if (PQstatus(st->conn) == CONNECTION_OK)
		pg_simple(st->conn, "ROLLBACK");
	return result;
}

/* One statement returning a single job row (or none: STORE_ENOTFOUND). */
static int pg_job_query(store *st, int q, const pg_args *a, store_job *out)
{
	PGresult *r = NULL;
	int result = pg_exec(st, q, a, &r);
	memset(out, 0, sizeof *out);
	if (result == STORE_OK)
		result = PQntuples(r) > 0 ? pg_row_job(r, 0, out) : STORE_ENOTFOUND;
	PQclear(r);
	return result;
}

/* A statement whose one value is a count (*n), or the count of rows it changed. */
static int pg_count(store *st, int q, const pg_args *a, long long *n, int changed)
{
	PGresult *r = NULL;
	int result = pg_exec(st, q, a, &r);
	*n = 0;
	if (result == STORE_OK)
		*n = changed ? strtoll(PQcmdTuples(r), NULL, 10)
			     : (PQntuples(r) > 0 ? pg_ll(r, 0, 0) : 0);
	PQclear(r);
	return result;
}

static int pg_notify(store *st, char event, const char *job_id)
{
	char payload[48];
	pg_args a = {0};
	snprintf(payload, sizeof payload, "%c:%s", event, job_id ? job_id : "");
	pa_s(&a, payload);
	return pg_exec(st, Q_NOTIFY, &a, NULL);
}

/* Announces every id in column 0 of r as ended. */
static int pg_notify_rows(store *st, const PGresult *r, char event)
{
	int result = STORE_OK;
	for (int i = 0; r && result == STORE_OK && i < PQntuples(r); i++)
		result = pg_notify(st, event, PQgetvalue(r, i, 0));
	return result;
}

/* ---- Open, migrate, close -------------------------------------------------------------- */

/* Applies the migrations this build knows under the advisory lock. */
static int pg_migrate(PGconn *c, char *err, size_t errlen)
{
	int result = STORE_EDB;
	int locked = 0;
	PGresult *r = NULL;
	char lock_sql[80], set[96];
	snprintf(lock_sql, sizeof lock_sql, "SELECT pg_advisory_lock(%lld)", PG_MIGRATE_LOCK);
	r = PQexec(c, lock_sql);
	locked = r && PQresultStatus(r) == PGRES_TUPLES_OK;
	PQclear(r);
	r = NULL;
	if (!locked ||
	    pg_simple(c, "CREATE TABLE IF NOT EXISTS drilldyn_schema (version integer NOT NULL)") !=
		    STORE_OK) {
		snprintf(err, errlen, "cannot prepare the schema: %s", PQerrorMessage(c));
		goto out;
	}
	r = PQexec(c, "SELECT version FROM drilldyn_schema");
	if (!r || PQresultStatus(r) != PGRES_TUPLES_OK) {
		snprintf(err, errlen, "cannot read the schema version: %s", PQerrorMessage(c));
		goto out;
	}
	int version = PQntuples(r) > 0 ? (int)pg_ll(r, 0, 0) : -1;
	PQclear(r);
	r = NULL;
	if (version < 0 &&
	    pg_simple(c, "INSERT INTO drilldyn_schema (version) VALUES (0)") != STORE_OK) {
		snprintf(err, errlen, "cannot start the schema: %s", PQerrorMessage(c));
		goto out;
	}
	if (version < 0)
		version = 0;
	if (version > PG_NMIGRATIONS) {
		snprintf(err, errlen, "database schema version %d is newer than this server (%d)",
			 version, PG_NMIGRATIONS);
		goto out;
	}
	for (int v = version; v < PG_NMIGRATIONS; v++) {
		snprintf(set, sizeof set, "UPDATE drilldyn_schema SET version = %d", v + 1);
		/* each migration and its version bump commit together (DDL is transactional) */
		if (pg_simple(c, "BEGIN") != STORE_OK || pg_simple(c, pg_migrations[v]) != STORE_OK ||
		    pg_simple(c, set) != STORE_OK || pg_simple(c, "COMMIT") != STORE_OK) {
			snprintf(err, errlen, "migration to schema %d failed: %s", v + 1,
				 PQerrorMessage(c));
			pg_simple(c, "ROLLBACK");
			goto out;
		}
	}
	result = STORE_OK;
out:
	PQclear(r);
	if (locked) {
		snprintf(lock_sql, sizeof lock_sql, "SELECT pg_advisory_unlock(%lld)",
			 PG_MIGRATE_LOCK);
		PQclear(PQexec(c, lock_sql));
	}
	return result;
}

static void pg_stop_listener(store *st);

static void pg_close(store *st)
{
	if (!st)
		return;
	pg_stop_listener(st);
	PQfinish(st->conn);
	free(st->conninfo);
	pthread_mutex_destroy(&st->lock);
	free(st);
}

static const store_ops store_pg_ops;

int store_pg_open(const char *conninfo, store **out, char *err, size_t errlen)
{
	int result = STORE_EDB;
	store *st = calloc(1, sizeof *st);
	*out = NULL;
	snprintf(err, errlen, "%s", "");
	if (!st || !(st->conninfo = strdup(conninfo))) {
		result = STORE_ENOMEM;
		goto out;
	}
	st->ops = &store_pg_ops;
	pthread_mutex_init(&st->lock, NULL);
	if (!(st->conn = pg_connect(conninfo, err, errlen))) {
		result = STORE_EUNAVAILABLE;
		goto out;
	}
	if ((result = pg_migrate(st->conn, err, errlen)) != STORE_OK)
		goto out;
	if ((result = pg_prepare_all(st->conn)) != STORE_OK) {
		snprintf(err, errlen, "cannot prepare the statements: %s", PQerrorMessage(st->conn));
		goto out;
	}
	*out = st;
	st = NULL;
out:
	pg_close(st);
	return result;
}

int store_pg_available(void)
{
	return 1;
}

/* ---- Jobs ------------------------------------------------------------------------------ */

/* owner (when given) owns obj_id from now. Under lock, in a transaction or not. */
static int pg_owner_add_locked(store *st, const char *obj_id, const char *owner)
{
	pg_args a = {0};
	if (!owner)
		return STORE_OK;
	pa_s(&a, obj_id);
	pa_s(&a, owner);
	return pg_exec(st, Q_OWNER_ADD, &a, NULL);
}

static int pg_job_submit(store *st, const char *owner, double cost_s, const char *kind,
			 const char *cache_key, const char *canonical, const char *label,
			 int queue_max, store_job *out, int *existing)
{
	int result;
	char id[40];
	long long queued = 0;
	pg_args k = {0}, a = {0};
	memset(out, 0, sizeof *out);
	*existing = 0;
	pa_s(&k, cache_key);
	pthread_mutex_lock(&st->lock);
	if ((result = pg_begin(st)) != STORE_OK)
		goto out;
	result = pg_job_query(st, Q_FIND_KEY, &k, out);
	if (result == STORE_ENOTFOUND) {
		if ((result = pg_count(st, Q_COUNT_QUEUED, NULL, &queued, 0)) != STORE_OK)
			goto out;
		if (queued >= queue_max) {
			result = STORE_EFULL;
			goto out;
		}
		if ((result = store_random_id(id, 'j')) != STORE_OK)
			goto out;
		pa_s(&a, id);
		pa_s(&a, kind);
		pa_s(&a, cache_key);
		pa_s(&a, canonical);
		pa_s(&a, label);
		pa_ll(&a, 0);
		pa_d(&a, cost_s);
		result = pg_job_query(st, Q_INSERT, &a, out);
		if (result == STORE_OK)
			result = pg_notify(st, 'Q', id);
		if (result == STORE_ENOTFOUND) { /* another node queued it meanwhile */
			result = pg_job_query(st, Q_FIND_KEY, &k, out);
			*existing = result == STORE_OK;
		}
	} else if (result == STORE_OK) {
		*existing = 1;
		if (out->state == JOB_QUEUED) {
			pg_args p = {0};
			pa_s(&p, out->id);
			result = pg_exec(st, Q_PROMOTE, &p, NULL);
		}
	}
	/* the submitter owns the job, new or a cache hit, in the same transaction */
	if (result == STORE_OK)
		result = pg_owner_add_locked(st, out->id, owner);
out:
	/* committed (synchronous_commit) before the client hears of the job */
	result = pg_end(st, result);
	if (result != STORE_OK) {
		store_job_clear(out);
		*existing = 0;
	}
	pthread_mutex_unlock(&st->lock);
	return result;
}

static int pg_job_find_by_key(store *st, const char *cache_key, store_job *out)
{
	pg_args a = {0};
	pa_s(&a, cache_key);
	pthread_mutex_lock(&st->lock);
	int result = pg_job_query(st, Q_FIND_KEY, &a, out);
	pthread_mutex_unlock(&st->lock);
	return result;
}

static int pg_job_get(store *st, const char *id, store_job *out)
{
	pg_args a = {0};
	pa_s(&a, id);
	pthread_mutex_lock(&st->lock);
	int result = pg_job_query(st, Q_GET, &a, out);
	pthread_mutex_unlock(&st->lock);
	return result;
}

static int pg_job_list(store *st, const char *owner, const char *kind, int state,
		       const char *before, int limit, store_job **jobs, int *n)
{
	int result = STORE_OK;
	store_job *v = NULL;
	int count = 0;
	long long seq = 0;
	PGresult *r = NULL;
	pg_args a = {0}, b = {0};
	*jobs = NULL;
	*n = 0;
	if (limit < 1)
		limit = 1;
	pthread_mutex_lock(&st->lock);
	if (before) {
		pa_s(&b, before);
		if ((result = pg_exec(st, Q_SEQ_OF, &b, &r)) != STORE_OK)
			goto out;
		if (PQntuples(r) == 0) {
			result = STORE_ENOTFOUND;
			goto out;
		}
		seq = pg_ll(r, 0, 0);
		PQclear(r);
		r = NULL;
	}
	pa_s(&a, kind);
	pa_s(&a, state >= 0 ? store_state_name(state) : NULL);
	if (before)
		pa_ll(&a, seq);
	else
		pa_s(&a, NULL);
	pa_ll(&a, limit);
	pa_s(&a, owner);
	if ((result = pg_exec(st, Q_LIST, &a, &r)) != STORE_OK)
		goto out;
	if (!(v = calloc((size_t)limit, sizeof *v))) {
		result = STORE_ENOMEM;
		goto out;
	}
	for (int i = 0; i < PQntuples(r) && count < limit; i++) {
		if ((result = pg_row_job(r, i, &v[count])) != STORE_OK)
			goto out;
		count++;
	}
out:
	PQclear(r);
	pthread_mutex_unlock(&st->lock);
	if (result == STORE_OK) {
		*jobs = v;
		*n = count;
	} else {
		store_job_list_free(v, count);
	}
	return result;
}

/* Interactive jobs and batches take turns, and batches among themselves, as in the SQLite
 * backend (Q_CLAIM orders them); the turn is the store's (table claim_turn), shared by all
 * nodes, and SKIP LOCKED keeps nodes off each other's rows. One statement, so atomic; a
 * lost claim costs nothing (store.h). */
static int pg_job_claim_many(store *st, const char *owner, int lease_s, int max,
			     store_job *out, int *n)
{
	int result;
	PGresult *r = NULL;
	pg_args a = {0};
	*n = 0;
	if (max < 1)
		max = 1;
	pthread_mutex_lock(&st->lock);
	pa_s(&a, owner);
	pa_ll(&a, lease_s);
	pa_ll(&a, max);
	if ((result = pg_exec(st, Q_CLAIM, &a, &r)) != STORE_OK)
		goto out;
	if (PQntuples(r) == 0) {
		result = STORE_ENOTFOUND;
		goto out;
	}
	for (int i = 0; i < PQntuples(r) && i < max; i++) {
		if ((result = pg_row_job(r, i, &out[i])) != STORE_OK)
			goto out; /* out of memory: the leases expire and recovery re-queues */
		(*n)++;
	}
out:
	PQclear(r);
	pthread_mutex_unlock(&st->lock);
	if (result != STORE_OK) {
		for (int i = 0; i < *n; i++)
			store_job_clear(&out[i]);
		*n = 0;
	}
	return result;
}

static int pg_job_claim(store *st, const char *owner, int lease_s, store_job *out)
{
	int n = 0;
	memset(out, 0, sizeof *out);
	return pg_job_claim_many(st, owner, lease_s, 1, out, &n);
}

/* An UPDATE on one leased job: STORE_ECONFLICT when it changed nothing (lease lost). */
static int pg_lease_update(store *st, int q, const pg_args *a)
{
	long long changed = 0;
	pthread_mutex_lock(&st->lock);
	int result = pg_count(st, q, a, &changed, 1);
	if (result == STORE_OK && changed == 0)
		result = STORE_ECONFLICT;
	pthread_mutex_unlock(&st->lock);
	return result;
}

static int pg_job_renew(store *st, const char *id, const char *owner, int lease_s)
{
	pg_args a = {0};
	pa_s(&a, id);
	pa_s(&a, owner);
	pa_ll(&a, lease_s);
	return pg_lease_update(st, Q_RENEW, &a);
}

static int pg_job_progress(store *st, const char *id, const char *owner, double progress)
{
	pg_args a = {0};
	if (!(progress >= 0))
		progress = 0;
	if (progress > 1)
		progress = 1;
	pa_s(&a, id);
	pa_s(&a, owner);
	pa_d(&a, progress);
	return pg_lease_update(st, Q_PROGRESS, &a);
}

static int pg_job_requeue(store *st, const char *id, const char *owner, int count_attempt)
{
	pg_args a = {0};
	pa_s(&a, id);
	pa_s(&a, owner);
	pa_ll(&a, count_attempt ? 1 : 0);
	int result = pg_lease_update(st, Q_REQUEUE, &a);
	if (result == STORE_OK) {
		pthread_mutex_lock(&st->lock);
		pg_notify(st, 'Q', id); /* a wake-up hint: losing it costs one idle period */
		pthread_mutex_unlock(&st->lock);
	}
	return result;
}

/* Ends one job inside the caller's transaction: STORE_ECONFLICT when the lease was lost
 * (nothing written for it). Under st->lock. */
static int pg_finish_one(store *st, const char *owner, const store_finish *f)
{
	int result;
	long long changed = 0;
	pg_args a = {0}, r = {0};
	pa_s(&a, f->id);
	pa_s(&a, owner);
	pa_s(&a, store_state_name(f->state));
	pa_s(&a, f->state == JOB_SUCCEEDED ? NULL : f->error_code);
	pa_s(&a, f->state == JOB_SUCCEEDED ? NULL : f->error_message);
	if ((result = pg_count(st, Q_FINISH, &a, &changed, 1)) != STORE_OK)
		goto out;
	if (changed == 0) {
		result = STORE_ECONFLICT;
		goto out;
	}
	if (f->state == JOB_SUCCEEDED) {
		pa_s(&r, f->id);
		pa_s(&r, f->result_json ? f->result_json : "{}");
		pa_s(&r, f->headline_json);
		if ((result = pg_exec(st, Q_RESULT_INSERT, &r, NULL)) != STORE_OK)
			goto out;
	}
	result = pg_notify(st, 'E', f->id);
out:
	return result;
}

/* Group commit: one transaction, so one WAL flush (synchronous_commit) for the group. */
static int pg_job_finish_many(store *st, const char *owner, store_finish *f, int n)
{
	int result = STORE_OK;
	if (n <= 0)
		return STORE_OK;
	pthread_mutex_lock(&st->lock);
	if ((result = pg_begin(st)) != STORE_OK)
		goto out;
	for (int i = 0; i < n; i++) {
		f[i].status = pg_finish_one(st, owner, &f[i]);
		if (f[i].status != STORE_OK && f[i].status != STORE_ECONFLICT) {
			result = f[i].status;
			goto out;
		}
	}
out:
	result = pg_end(st, result);
	if (result != STORE_OK)
		for (int i = 0; i < n; i++)
			f[i].status = result;
	pthread_mutex_unlock(&st->lock);
	return result;
}

static int pg_job_finish(store *st, const char *id, const char *owner, int state,
			 const char *result_json, const char *headline_json,
			 const char *error_code, const char *error_message)
{
	store_finish f = {id, state, result_json, headline_json, error_code, error_message, 0};
	int result = pg_job_finish_many(st, owner, &f, 1);
	return result == STORE_OK ? f.status : result;
}

static int pg_job_set_error_path(store *st, const char *job_id, const char *path)
{
	pg_args a = {0};
	pa_s(&a, job_id);
	pa_s(&a, path && path[0] ? path : NULL);
	pthread_mutex_lock(&st->lock);
	int result = pg_exec(st, Q_SET_ERROR_PATH, &a, NULL);
	pthread_mutex_unlock(&st->lock);
	return result;
}

static int pg_job_cancel(store *st, const char *id, const char *owner, int *prev_state,
			 int *cancelled)
{
	int result;
	PGresult *r = NULL;
	pg_args a = {0}, o = {0};
	long long mine = 0, others = 0;
	*prev_state = -1;
	*cancelled = 0;
	pa_s(&a, id);
	pa_s(&o, id);
	pa_s(&o, owner);
	pthread_mutex_lock(&st->lock);
	if ((result = pg_begin(st)) != STORE_OK)
		goto out;
	if ((result = pg_exec(st, Q_STATUS_OF, &a, &r)) != STORE_OK)
		goto out;
	if (PQntuples(r) == 0) {
		result = STORE_ENOTFOUND;
		goto out;
	}
	*prev_state = store_state_parse(pg_val(r, 0, 0));
	if (owner && ((result = pg_count(st, Q_OWNER_CHECK, &o, &mine, 0)) != STORE_OK ||
		      mine == 0)) {
		result = result == STORE_OK ? STORE_ENOTFOUND : result; /* not this key's */
		*prev_state = -1;
		goto out;
	}
	if (store_state_final(*prev_state)) {
		result = STORE_ECONFLICT;
		goto out;
	}
	if (owner) { /* this owner withdraws; the job goes when no other owner waits on it */
		if ((result = pg_count(st, Q_OWNER_OTHERS, &o, &others, 0)) != STORE_OK ||
		    (result = pg_exec(st, Q_OWNER_DEL, &o, NULL)) != STORE_OK || others > 0)
			goto out;
	}
	*cancelled = 1;
	if ((result = pg_exec(st, Q_CANCEL, &a, NULL)) != STORE_OK)
		goto out;
	result = pg_notify(st, 'E', id);
out:
	PQclear(r);
	result = pg_end(st, result);
	if (result != STORE_OK)
		*cancelled = 0;
	pthread_mutex_unlock(&st->lock);
	return result;
}

static int pg_requeue_expired(store *st, int max_attempts, int *requeued, int *failed)
{
	int result;
	PGresult *r = NULL;
	long long n = 0;
	pg_args a = {0};
	pa_ll(&a, max_attempts);
	if (requeued)
		*requeued = 0;
	if (failed)
		*failed = 0;
	pthread_mutex_lock(&st->lock);
	if ((result = pg_begin(st)) != STORE_OK)
		goto out;
	if ((result = pg_exec(st, Q_EXPIRE_FAIL, &a, &r)) != STORE_OK)
		goto out;
	if (failed)
		*failed = PQntuples(r);
	if ((result = pg_notify_rows(st, r, 'E')) != STORE_OK)
		goto out;
	if ((result = pg_count(st, Q_EXPIRE_REQUEUE, NULL, &n, 1)) != STORE_OK)
		goto out;
	if (requeued)
		*requeued = (int)n;
	if (n > 0)
		result = pg_notify(st, 'Q', "");
out:
	PQclear(r);
	result = pg_end(st, result);
	if (result != STORE_OK && requeued)
		*requeued = 0;
	if (result != STORE_OK && failed)
		*failed = 0;
	pthread_mutex_unlock(&st->lock);
	return result;
}

/* Shared store: a running job leased by another owner may be another node's, alive. Jobs
 * of a node that is gone come back by lease expiry (store_requeue_expired), so nothing is
 * taken here. */
static int pg_requeue_orphans(store *st, const char *owner, int *requeued)
{
	if (requeued)
		*requeued = 0;
	return STORE_OK;
}

static int pg_result_get(store *st, const char *id, char **json)
{
	PGresult *r = NULL;
	pg_args a = {0};
	int oom = 0;
	*json = NULL;
	pa_s(&a, id);
	pthread_mutex_lock(&st->lock);
	int result = pg_exec(st, Q_RESULT_GET, &a, &r);
	if (result == STORE_OK && PQntuples(r) == 0)
		result = STORE_ENOTFOUND;
	if (result == STORE_OK) {
		*json = pg_dup(r, 0, 0, &oom);
		result = *json ? STORE_OK : STORE_ENOMEM;
	}
	PQclear(r);
	pthread_mutex_unlock(&st->lock);
	return result;
}

static int pg_counts(store *st, long long counts[JOB_NSTATES])
{
	PGresult *r = NULL;
	for (int i = 0; i < JOB_NSTATES; i++)
		counts[i] = 0;
	pthread_mutex_lock(&st->lock);
	int result = pg_exec(st, Q_COUNTS, NULL, &r);
	for (int i = 0; result == STORE_OK && i < PQntuples(r); i++) {
		int k = store_state_parse(pg_val(r, i, 0));
		if (k >= 0)
			counts[k] = pg_ll(r, i, 1);
	}
	PQclear(r);
	pthread_mutex_unlock(&st->lock);
	return result;
}

/* ---- Batches ------------------------------------------------------------------------------ */

/* A case of a batch: the live job of its cache key (*cached = 1), else a new queued job
 * of batch bseq. *full when the queue would pass its cap. Under lock, in a transaction. */
static int pg_batch_case(store *st, const store_batch_case *c, long long bseq, int may_insert,
			 char jid[40], int *cached)
{
	store_job j;
	pg_args k = {0}, a = {0};
	pa_s(&k, c->cache_key);
	int result = pg_job_query(st, Q_FIND_KEY, &k, &j);
	*cached = result == STORE_OK;
	if (result == STORE_ENOTFOUND) {
		if (!may_insert)
			return STORE_EFULL;
		if ((result = store_random_id(jid, 'j')) != STORE_OK)
			return result;
		pa_s(&a, jid);
		pa_s(&a, c->kind);
		pa_s(&a, c->cache_key);
		pa_s(&a, c->canonical);
		pa_s(&a, c->label);
		pa_ll(&a, bseq);
		pa_d(&a, c->cost_s);
		result = pg_job_query(st, Q_INSERT, &a, &j);
		if (result == STORE_ENOTFOUND) { /* another node queued it meanwhile */
			result = pg_job_query(st, Q_FIND_KEY, &k, &j);
			*cached = result == STORE_OK;
		}
	}
	if (result == STORE_OK)
		snprintf(jid, 40, "%s", j.id);
	store_job_clear(&j);
	return result;
}

static int pg_batch_submit(store *st, const char *owner, const char *label, const char *columns,
			   const store_batch_case *cases, int n, long long batch_queue_max,
			   char id[40], int *n_new, int *n_cached)
{
	int result;
	long long queued = 0, bseq = 0;
	PGresult *r = NULL;
	pg_args a = {0};
	*n_new = *n_cached = 0;
	id[0] = '\0';
	pthread_mutex_lock(&st->lock);
	if ((result = pg_begin(st)) != STORE_OK)
		goto out;
	if ((result = pg_count(st, Q_COUNT_QUEUED_BATCH, NULL, &queued, 0)) != STORE_OK)
		goto out;
	if ((result = store_random_id(id, 'b')) != STORE_OK)
		goto out;
	pa_s(&a, id);
	pa_s(&a, label);
	pa_s(&a, columns);
	pa_ll(&a, n);
	if ((result = pg_exec(st, Q_BATCH_INSERT, &a, &r)) != STORE_OK)
		goto out;
	bseq = pg_ll(r, 0, 0);
	for (int i = 0; i < n; i++) {
		char jid[40];
		int cached = 0;
		pg_args b = {0};
		result = pg_batch_case(st, &cases[i], bseq, queued + *n_new < batch_queue_max, jid,
				       &cached);
		if (result != STORE_OK)
			goto out;
		*n_cached += cached;
		*n_new += !cached;
		pa_ll(&b, bseq);
		pa_ll(&b, i);
		pa_s(&b, jid);
		pa_ll(&b, cached);
		pa_s(&b, cases[i].inputs);
		if ((result = pg_exec(st, Q_BATCH_JOB_INSERT, &b, NULL)) != STORE_OK)
			goto out;
	}
	if (owner) { /* the batch's owner owns it and each of its cases' jobs */
		pg_args ob = {0};
		pa_ll(&ob, bseq);
		pa_s(&ob, owner);
		if ((result = pg_owner_add_locked(st, id, owner)) != STORE_OK ||
		    (result = pg_exec(st, Q_OWNER_ADD_BATCH, &ob, NULL)) != STORE_OK)
			goto out;
	}
	if (*n_new > 0)
		result = pg_notify(st, 'Q', "");
out:
	PQclear(r);
	result = pg_end(st, result);
	if (result != STORE_OK) {
		id[0] = '\0';
		*n_new = *n_cached = 0;
	}
	pthread_mutex_unlock(&st->lock);
	return result;
}

static int pg_batch_get_locked(store *st, const char *id, store_batch *b)
{
	PGresult *r = NULL;
	pg_args a = {0};
	int oom = 0;
	memset(b, 0, sizeof *b);
	pa_s(&a, id);
	int result = pg_exec(st, Q_BATCH_GET, &a, &r);
	if (result == STORE_OK && PQntuples(r) == 0)
		result = STORE_ENOTFOUND;
	if (result == STORE_OK) {
		b->seq = pg_ll(r, 0, 0);
		pg_copy(r, 0, 1, b->id, sizeof b->id);
		b->label = pg_dup(r, 0, 2, &oom);
		b->columns = pg_dup(r, 0, 3, &oom);
		b->created_ms = pg_ll(r, 0, 4);
		b->n_cases = (int)pg_ll(r, 0, 5);
		if (oom)
			result = STORE_ENOMEM;
	}
	PQclear(r);
	return result;
}

static int pg_batch_list(store *st, const char *owner, const char *before, int limit,
			 store_batch **out, int *n)
{
	PGresult *r = NULL;
	pg_args a = {0};
	int oom = 0, count = 0, result;
	store_batch *v = NULL;
	*out = NULL;
	*n = 0;
	pa_s(&a, before);
	pa_s(&a, owner);
	pa_ll(&a, limit);
	pthread_mutex_lock(&st->lock);
	if ((result = pg_exec(st, Q_BATCH_LIST, &a, &r)) != STORE_OK)
		goto out;
	if (!(v = calloc(PQntuples(r) > 0 ? (size_t)PQntuples(r) : 1, sizeof *v))) {
		result = STORE_ENOMEM;
		goto out;
	}
	for (int i = 0; i < PQntuples(r) && i < limit; i++, count++) {
		store_batch *b = &v[i];
		b->seq = pg_ll(r, i, 0);
		pg_copy(r, i, 1, b->id, sizeof b->id);
		b->label = pg_dup(r, i, 2, &oom);
		b->columns = pg_dup(r, i, 3, &oom);
		b->created_ms = pg_ll(r, i, 4);
		b->n_cases = (int)pg_ll(r, i, 5);
		b->n_ended = (int)pg_ll(r, i, 6);
	}
	if (oom)
		result = STORE_ENOMEM;
out:
	PQclear(r);
	pthread_mutex_unlock(&st->lock);
	if (result == STORE_OK) {
		*out = v;
		*n = count;
	} else {
		store_batch_list_free(v, count);
	}
	return result;
}

static int pg_batch_get(store *st, const char *id, store_batch *b, store_batch_item **items,
			int *n)
{
	int result;
	int count = 0, oom = 0;
	store_batch_item *v = NULL;
	PGresult *r = NULL;
	pg_args a = {0};
	*items = NULL;
	*n = 0;
	pthread_mutex_lock(&st->lock);
	if ((result = pg_batch_get_locked(st, id, b)) != STORE_OK)
		goto out;
	if (!(v = calloc(b->n_cases > 0 ? (size_t)b->n_cases : 1, sizeof *v))) {
		result = STORE_ENOMEM;
		goto out;
	}
	pa_ll(&a, b->seq);
	if ((result = pg_exec(st, Q_BATCH_ITEMS, &a, &r)) != STORE_OK)
		goto out;
	for (int i = 0; i < PQntuples(r) && count < b->n_cases; i++) {
		store_batch_item *it = &v[count++];
		it->index = (int)pg_ll(r, i, 0);
		pg_copy(r, i, 1, it->job_id, sizeof it->job_id);
		it->cached = (int)pg_ll(r, i, 2);
		it->inputs = pg_dup(r, i, 3, &oom);
		pg_copy(r, i, 4, it->kind, sizeof it->kind);
		it->state = store_state_parse(pg_val(r, i, 5));
		it->progress = pg_val(r, i, 6) ? strtod(pg_val(r, i, 6), NULL) : 0;
		it->label = pg_dup(r, i, 7, &oom);
		pg_copy(r, i, 8, it->error_code, sizeof it->error_code);
		it->error_message = pg_dup(r, i, 9, &oom);
		it->headline = pg_dup(r, i, 10, &oom);
	}
	if (oom)
		result = STORE_ENOMEM;
	else if (count != b->n_cases)
		result = STORE_EDB;
out:
	PQclear(r);
	pthread_mutex_unlock(&st->lock);
	if (result == STORE_OK) {
		*items = v;
		*n = count;
	} else {
		store_batch_free(b, v, count);
	}
	return result;
}

static int pg_batch_cancel(store *st, const char *id, const char *owner, int *cancelled)
{
	store_batch b;
	PGresult *r = NULL;
	pg_args a = {0}, o = {0};
	long long mine = 0;
	*cancelled = 0;
	memset(&b, 0, sizeof b);
	pa_s(&o, id);
	pa_s(&o, owner);
	pthread_mutex_lock(&st->lock);
	int result = pg_begin(st);
	if (result == STORE_OK)
		result = pg_batch_get_locked(st, id, &b);
	if (result == STORE_OK && owner &&
	    (result = pg_count(st, Q_OWNER_CHECK, &o, &mine, 0)) == STORE_OK && mine == 0)
		result = STORE_ENOTFOUND;
	if (result == STORE_OK) {
		pa_ll(&a, b.seq);
		pa_s(&a, owner);
		result = pg_exec(st, Q_BATCH_CANCEL, &a, &r);
	}
	if (result == STORE_OK) {
		*cancelled = PQntuples(r);
		result = pg_notify_rows(st, r, 'E');
	}
	PQclear(r);
	result = pg_end(st, result);
	if (result != STORE_OK)
		*cancelled = 0;
	pthread_mutex_unlock(&st->lock);
	store_batch_free(&b, NULL, 0);
	return result;
}

/* ---- API keys and their rates ------------------------------------------------------------- */

static int pg_key_create(store *st, const char *id, const char *hash, const char *role,
			 const char *label, int rate_per_min, int max_active)
{
	pg_args a = {0};
	pa_s(&a, id);
	pa_s(&a, hash);
	pa_s(&a, role);
	pa_s(&a, label);
	pa_ll(&a, rate_per_min);
	pa_ll(&a, max_active);
	pthread_mutex_lock(&st->lock);
	int result = pg_exec(st, Q_KEY_INSERT, &a, NULL);
	pthread_mutex_unlock(&st->lock);
	/* the SQLite backend says "the database failed" for a duplicate key: say the same */
	return result == STORE_ECONFLICT ? STORE_EDB : result;
}

static int pg_key_revoke(store *st, const char *id)
{
	long long changed = 0;
	pg_args a = {0};
	pa_s(&a, id);
	pthread_mutex_lock(&st->lock);
	int result = pg_count(st, Q_KEY_REVOKE, &a, &changed, 1);
	pthread_mutex_unlock(&st->lock);
	return result == STORE_OK && changed == 0 ? STORE_ENOTFOUND : result;
}

static int pg_key_lookup(store *st, const char *hash, store_key *out)
{
	PGresult *r = NULL;
	pg_args a = {0};
	memset(out, 0, sizeof *out);
	pa_s(&a, hash);
	pthread_mutex_lock(&st->lock);
	int result = pg_exec(st, Q_KEY_LOOKUP, &a, &r);
	if (result == STORE_OK && PQntuples(r) == 0)
		result = STORE_ENOTFOUND;
	if (result == STORE_OK) {
		pg_copy(r, 0, 0, out->id, sizeof out->id);
		pg_copy(r, 0, 1, out->role, sizeof out->role);
		out->rate_per_min = (int)pg_ll(r, 0, 2);
		out->max_active = (int)pg_ll(r, 0, 3);
		out->revoked_ms = pg_ll(r, 0, 4);
		out->cost_budget = pg_ll(r, 0, 5);
		out->batch_cases_max = pg_ll(r, 0, 6);
	}
	PQclear(r);
	pthread_mutex_unlock(&st->lock);
	return result;
}

static int pg_key_list(store *st,
		       void (*each)(void *ctx, const store_key *k, const char *label,
				    long long created_ms),
		       void *ctx)
{
	PGresult *r = NULL;
	pthread_mutex_lock(&st->lock);
	int result = pg_exec(st, Q_KEY_LIST, NULL, &r);
	for (int i = 0; result == STORE_OK && i < PQntuples(r); i++) {
		store_key k;
		memset(&k, 0, sizeof k);
		pg_copy(r, i, 0, k.id, sizeof k.id);
		pg_copy(r, i, 1, k.role, sizeof k.role);
		k.rate_per_min = (int)pg_ll(r, i, 3);
		k.max_active = (int)pg_ll(r, i, 4);
		k.revoked_ms = pg_ll(r, i, 6);
		k.cost_budget = pg_ll(r, i, 7);
		k.batch_cases_max = pg_ll(r, i, 8);
		each(ctx, &k, pg_val(r, i, 2), pg_ll(r, i, 5));
	}
	PQclear(r);
	pthread_mutex_unlock(&st->lock);
	return result;
}

static int pg_count_active_by(store *st, const char *key_id, long long *n)
{
	pg_args a = {0};
	pa_s(&a, key_id);
	pthread_mutex_lock(&st->lock);
	int result = pg_count(st, Q_COUNT_ACTIVE_BY, &a, n, 0);
	pthread_mutex_unlock(&st->lock);
	return result;
}

static int pg_job_set_submitter(store *st, const char *job_id, const char *key_id)
{
	pg_args a = {0};
	pa_s(&a, job_id);
	pa_s(&a, key_id);
	pthread_mutex_lock(&st->lock);
	int result = pg_exec(st, Q_SET_SUBMITTER, &a, NULL);
	pthread_mutex_unlock(&st->lock);
	return result;
}

/* The key's token bucket, on the database's clock and under its row lock, so one key's
 * limit holds across every node (the in-process bucket of http.c, shared). */
static int pg_rate_take(store *st, const char *key_id, int per_min, int *wait_s)
{
	int result;
	PGresult *r = NULL;
	pg_args a = {0}, s = {0};
	*wait_s = 0;
	if (per_min <= 0)
		return STORE_OK;
	pa_s(&a, key_id);
	pa_ll(&a, per_min);
	pthread_mutex_lock(&st->lock);
	if ((result = pg_begin(st)) != STORE_OK)
		goto out;
	if ((result = pg_exec(st, Q_RATE_INIT, &a, NULL)) != STORE_OK ||
	    (result = pg_exec(st, Q_RATE_GET, &a, &r)) != STORE_OK)
		goto out;
	if (PQntuples(r) == 0) {
		result = STORE_EDB;
		goto out;
	}
	double tokens = strtod(PQgetvalue(r, 0, 0), NULL);
	if (tokens >= 1) {
		tokens -= 1;
	} else {
		*wait_s = (int)((1 - tokens) * 60.0 / per_min + 0.999);
		if (*wait_s < 1)
			*wait_s = 1;
	}
	pa_s(&s, key_id);
	pa_d(&s, tokens);
	pa_ll(&s, pg_ll(r, 0, 1));
	result = pg_exec(st, Q_RATE_SET, &s, NULL);
out:
	PQclear(r);
	result = pg_end(st, result);
	if (result != STORE_OK)
		*wait_s = 0;
	pthread_mutex_unlock(&st->lock);
	return result;
}

/* ---- Uploads: content-addressed rows of SRV_UPLOAD_CHUNK bytes ---------------------------- */
/* Each transfer uses its own short connection: a 200 MB upload must not hold the handle's
 * lock (and every other request of this node) for its duration. */

static int pg_side_exec(PGconn *c, const char *sql, int n, const char *const *v,
			const int *len, const int *fmt, int binary_out, PGresult **res)
{
	PGresult *r = PQexecParams(c, sql, n, NULL, v, len, fmt, binary_out);
	ExecStatusType s = r ? PQresultStatus(r) : PGRES_FATAL_ERROR;
	int result = s == PGRES_COMMAND_OK || s == PGRES_TUPLES_OK ? STORE_OK : pg_status_of(c, r);
	if (result == STORE_OK && res)
		*res = r;
	else
		PQclear(r);
	return result;
}

static int pg_upload_exists(store *st, const char *id)
{
	long long one = 0;
	pg_args a = {0};
	pa_s(&a, id);
	pthread_mutex_lock(&st->lock);
	int result = pg_count(st, Q_UPLOAD_EXISTS, &a, &one, 0);
	pthread_mutex_unlock(&st->lock);
	return result == STORE_OK && one != 1 ? STORE_ENOTFOUND : result;
}

static int pg_upload_put(store *st, const char *id, FILE *f, unsigned long long size)
{
	int result = STORE_EUNAVAILABLE;
	char err[256], num[2][32];
	unsigned char *buf = malloc(SRV_UPLOAD_CHUNK);
	PGconn *c = pg_connect(st->conninfo, err, sizeof err);
	PGresult *r = NULL;
	int in_tx = 0;
	if (!buf) {
		result = STORE_ENOMEM;
		goto out;
	}
	if (!c || (result = pg_simple(c, "BEGIN")) != STORE_OK)
		goto out;
	in_tx = 1;
	snprintf(num[0], sizeof num[0], "%llu", size);
	const char *v[3] = {id, num[0], NULL};
	if ((result = pg_side_exec(c, "INSERT INTO uploads (id, size, created_at) VALUES ($1, $2, "
				      PG_NOW ") ON CONFLICT (id) DO NOTHING",
				   2, v, NULL, NULL, 0, &r)) != STORE_OK)
		goto out;
	/* stored by another node meanwhile (its commit came first): the same bytes */
	int fresh = strcmp(PQcmdTuples(r), "1") == 0;
	PQclear(r);
	r = NULL;
	size_t n;
	unsigned long long total = 0;
	for (int idx = 0; fresh && (n = fread(buf, 1, SRV_UPLOAD_CHUNK, f)) > 0; idx++) {
		const int len[3] = {0, 0, (int)n}, fmt[3] = {0, 0, 1};
		snprintf(num[1], sizeof num[1], "%d", idx);
		v[1] = num[1];
		v[2] = (const char *)buf;
		if ((result = pg_side_exec(c, "INSERT INTO upload_chunks (upload_id, idx, data)"
					      " VALUES ($1, $2, $3)",
					   3, v, len, fmt, 0, NULL)) != STORE_OK)
			goto out;
		total += n;
	}
	if (fresh && (ferror(f) || total != size)) {
		result = STORE_EDB;
		goto out;
	}
	result = pg_simple(c, "COMMIT");
	in_tx = 0;
out:
	if (in_tx && c && PQstatus(c) == CONNECTION_OK)
		pg_simple(c, "ROLLBACK");
	PQclear(r);
	PQfinish(c);
	free(buf);
	return result;
}

static int pg_upload_get(store *st, const char *id, FILE *f, unsigned long long *size)
{
	int result = STORE_EUNAVAILABLE;
	char err[256], num[32];
	PGconn *c = pg_connect(st->conninfo, err, sizeof err);
	PGresult *r = NULL;
	unsigned long long want = 0;
	const char *v[2] = {id, num};
	*size = 0;
	if (!c || (result = pg_side_exec(c, "SELECT size FROM uploads WHERE id = $1", 1, v, NULL,
					 NULL, 0, &r)) != STORE_OK)
		goto out;
	if (PQntuples(r) == 0) {
		result = STORE_ENOTFOUND;
		goto out;
	}
	want = strtoull(PQgetvalue(r, 0, 0), NULL, 10);
	/* one chunk per query, in binary: memory stays at one chunk for any size */
	for (int idx = 0; result == STORE_OK && *size < want; idx++) {
		PQclear(r);
		r = NULL;
		snprintf(num, sizeof num, "%d", idx);
		if ((result = pg_side_exec(c, "SELECT data FROM upload_chunks WHERE upload_id = $1"
					      " AND idx = $2",
					   2, v, NULL, NULL, 1, &r)) != STORE_OK)
			goto out;
		if (PQntuples(r) == 0) {
			result = STORE_EDB;
			goto out;
		}
		size_t n = (size_t)PQgetlength(r, 0, 0);
		if (n == 0 || fwrite(PQgetvalue(r, 0, 0), 1, n, f) != n) {
			result = n == 0 ? STORE_EDB : STORE_ENOSPACE;
			goto out;
		}
		*size += n;
	}
	if (result == STORE_OK && *size != want)
		result = STORE_EDB;
out:
	PQclear(r);
	PQfinish(c);
	return result;
}

/* ---- Events: LISTEN on a connection of the listener thread's own ----------------------- */

static void pg_dispatch(store *st, PGconn *c)
{
	PGnotify *n;
	PQconsumeInput(c);
	while ((n = PQnotifies(c)) != NULL) {
		const char *p = n->extra ? n->extra : "";
		int event = p[0] == 'E' ? STORE_EVENT_ENDED : p[0] == 'Q' ? STORE_EVENT_QUEUED : 0;
		if (event && p[1] == ':')
			st->on_event(st->event_ctx, event, p + 2);
		PQfreemem(n);
	}
}

static void *pg_listener(void *arg)
{
	store *st = arg;
	PGconn *c = NULL;
	char err[256];
	while (!atomic_load(&st->stop)) {
		if (!c || PQstatus(c) != CONNECTION_OK) {
			PQfinish(c);
			c = pg_connect(st->conninfo, err, sizeof err);
			if (!c || pg_simple(c, "LISTEN " PG_CHANNEL) != STORE_OK) {
				PQfinish(c);
				c = NULL;
				usleep((useconds_t)(PG_RECONNECT_S * 1e6));
				continue;
			}
			/* jobs queued while disconnected: idle workers look again (a waiter whose
			 * job ended meanwhile answers at its deadline, with the final state) */
			st->on_event(st->event_ctx, STORE_EVENT_QUEUED, "");
		}
		struct pollfd p = {.fd = PQsocket(c), .events = POLLIN};
		if (poll(&p, 1, PG_LISTEN_POLL_MS) > 0)
			pg_dispatch(st, c);
	}
	PQfinish(c);
	return NULL;
}

static void pg_stop_listener(store *st)
{
	if (st->listener_started) {
		atomic_store(&st->stop, 1);
		pthread_join(st->listener, NULL);
		st->listener_started = 0;
	}
}

static int pg_set_listener(store *st, void (*on_event)(void *ctx, int event, const char *job_id),
			   void *ctx)
{
	pg_stop_listener(st);
	if (!on_event)
		return STORE_OK;
	atomic_store(&st->stop, 0);
	st->on_event = on_event;
	st->event_ctx = ctx;
	if (pthread_create(&st->listener, NULL, pg_listener, st) != 0)
		return STORE_ENOMEM;
	st->listener_started = 1;
	return STORE_OK;
}

/* ---- Operations ----------------------------------------------------------------------------- */

static int pg_backup(store *st, const char *path, char *err, size_t errlen)
{
	snprintf(err, errlen, "a PostgreSQL store is backed up with pg_dump (README, operations), "
			      "not by drilldyn backup");
	return STORE_EDB;
}

/* Consistency a node relies on: every succeeded job has its result, every upload all its
 * bytes. "ok" in msg when both hold. */
static int pg_integrity(store *st, char *msg, size_t cap)
{
	long long no_result = 0, short_uploads = 0;
	pthread_mutex_lock(&st->lock);
	int result = pg_count(st, Q_CHECK_RESULTS, NULL, &no_result, 0);
	if (result == STORE_OK)
		result = pg_count(st, Q_CHECK_UPLOADS, NULL, &short_uploads, 0);
	pthread_mutex_unlock(&st->lock);
	if (result != STORE_OK)
		snprintf(msg, cap, "%s", store_strerror(result));
	else if (no_result || short_uploads)
		snprintf(msg, cap, "%lld succeeded jobs without a result, %lld incomplete uploads",
			 no_result, short_uploads);
	else
		snprintf(msg, cap, "ok");
	return result == STORE_OK && (no_result || short_uploads) ? STORE_EDB : result;
}

static int pg_size(store *st, long long *bytes)
{
	pthread_mutex_lock(&st->lock);
	int result = pg_count(st, Q_SIZE, NULL, bytes, 0);
	pthread_mutex_unlock(&st->lock);
	return result;
}

/* ---- Tenancy, budgets and retention (issue 19) --------------------------------------- */

static int pg_owner_add(store *st, const char *obj_id, const char *key_id)
{
	pthread_mutex_lock(&st->lock);
	int result = pg_owner_add_locked(st, obj_id, key_id);
	pthread_mutex_unlock(&st->lock);
	return result;
}

static int pg_owner_check(store *st, const char *obj_id, const char *key_id)
{
	long long n = 0;
	pg_args a = {0};
	pa_s(&a, obj_id);
	pa_s(&a, key_id);
	pthread_mutex_lock(&st->lock);
	int result = pg_count(st, Q_OWNER_CHECK, &a, &n, 0);
	pthread_mutex_unlock(&st->lock);
	return result == STORE_OK && n == 0 ? STORE_ENOTFOUND : result;
}

static int pg_key_usage(store *st, const char *key_id, double *cost_s, long long *batch_cases)
{
	PGresult *r = NULL;
	pg_args a = {0};
	pa_s(&a, key_id);
	pthread_mutex_lock(&st->lock);
	int result = pg_exec(st, Q_USAGE_COST, &a, &r);
	if (result == STORE_OK && PQntuples(r) > 0 && pg_val(r, 0, 0))
		*cost_s = strtod(pg_val(r, 0, 0), NULL);
	if (result == STORE_OK)
		result = pg_count(st, Q_USAGE_CASES, &a, batch_cases, 0);
	PQclear(r);
	pthread_mutex_unlock(&st->lock);
	return result;
}

static int pg_key_set_budget(store *st, const char *key_id, long long cost_budget_s,
			     long long batch_cases_max)
{
	long long changed = 0;
	pg_args a = {0};
	pa_s(&a, key_id);
	pa_ll(&a, cost_budget_s);
	pa_ll(&a, batch_cases_max);
	pthread_mutex_lock(&st->lock);
	int result = pg_count(st, Q_KEY_BUDGET, &a, &changed, 1);
	pthread_mutex_unlock(&st->lock);
	return result == STORE_OK && changed == 0 ? STORE_ENOTFOUND : result;
}

static int pg_live_bytes(store *st, long long *bytes)
{
	pthread_mutex_lock(&st->lock);
	int result = pg_count(st, Q_LIVE_BYTES, NULL, bytes, 0);
	pthread_mutex_unlock(&st->lock);
	return result;
}

static int pg_upload_referenced(store *st, const char *id)
{
	long long n = 0;
	pg_args a = {0};
	pa_s(&a, id);
	pthread_mutex_lock(&st->lock);
	int result = pg_count(st, Q_UPLOAD_REF, &a, &n, 0);
	pthread_mutex_unlock(&st->lock);
	return result == STORE_OK && n == 0 ? STORE_ENOTFOUND : result;
}

/* Prune statement q (with $1 = x when x >= 0); the rows it changed into *changes. */
static int pg_prune_step(store *st, int q, long long x, long long *changes)
{
	long long n = 0;
	pg_args a = {0};
	if (x >= 0)
		pa_ll(&a, x);
	int result = pg_count(st, q, x >= 0 ? &a : NULL, &n, 1);
	if (changes)
		*changes = n;
	return result;
}

/* Calls o->each(what, id) for each id query q lists (with $1 = x when x >= 0); the count
 * into *count, the result (to PQclear) into *res when given. */
static int pg_prune_list(store *st, int q, long long x, const store_prune_opts *o,
			 const char *what, long long *count, PGresult **res)
{
	PGresult *r = NULL;
	pg_args a = {0};
	if (x >= 0)
		pa_ll(&a, x);
	int result = pg_exec(st, q, x >= 0 ? &a : NULL, &r);
	*count = result == STORE_OK ? PQntuples(r) : 0;
	for (long long i = 0; o->each && i < *count; i++)
		o->each(o->ctx, what, pg_val(r, (int)i, 0));
	if (res)
		*res = r;
	else
		PQclear(r);
	return result;
}

/* As store_sqlite.c's store_prune_marked: the marked jobs go, whole batches only. */
static int pg_prune_marked(store *st, const store_prune_opts *o, store_prune_report *r,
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
		result = pg_prune_step(st, Q_PRUNE_KEEP, -1, &changed);
	if (result == STORE_OK)
		result = pg_prune_list(st, Q_PRUNE_LIST_JOBS, -1, o, "job", njobs, NULL);
	if (result == STORE_OK)
		result = pg_prune_list(st, Q_PRUNE_LIST_BATCHES, -1, o, "batch", &nb, NULL);
	for (size_t i = 0; result == STORE_OK && i < sizeof del / sizeof del[0]; i++)
		result = pg_prune_step(st, del[i], -1, NULL);
	r->jobs += *njobs;
	r->batches += nb;
	return result;
}

static int pg_prune(store *st, const store_prune_opts *o, store_prune_report *r)
{
	long long live = 0, n = 0, marked = 0, nu = 0;
	PGresult *ur = NULL;
	pthread_mutex_lock(&st->lock);
	int result = pg_begin(st);
	if (result == STORE_OK)
		result = pg_exec(st, Q_PRUNE_LOCK, NULL, NULL);
	if (result == STORE_OK)
		result = pg_count(st, Q_LIVE_BYTES, NULL, &r->bytes_before, 0);
	if (result == STORE_OK && o->older_than_ms > 0 &&
	    (result = pg_prune_step(st, Q_PRUNE_AGE, o->older_than_ms, NULL)) == STORE_OK)
		result = pg_prune_marked(st, o, r, &n);
	for (long long group = 1; result == STORE_OK && o->max_bytes > 0;) {
		if ((result = pg_count(st, Q_LIVE_BYTES, NULL, &live, 0)) != STORE_OK ||
		    live <= o->max_bytes)
			break;
		if ((result = pg_prune_step(st, Q_PRUNE_OLDEST, group, &marked)) != STORE_OK ||
		    (result = pg_prune_marked(st, o, r, &n)) != STORE_OK)
			break;
		if (n == 0 && marked < group)
			break;
		if (group < STORE_PRUNE_GROUP_MAX)
			group *= 2;
	}
	if (result == STORE_OK && o->uploads_before_ms > 0)
		result = pg_prune_list(st, Q_PRUNE_LIST_UPLOADS, o->uploads_before_ms, o, "upload",
				       &nu, &ur);
	for (long long i = 0; result == STORE_OK && i < nu; i++) {
		pg_args a = {0};
		pa_s(&a, pg_val(ur, (int)i, 0));
		if ((result = pg_exec(st, Q_PRUNE_DEL_UPLOAD_OWNERS, &a, NULL)) == STORE_OK)
			result = pg_exec(st, Q_PRUNE_DEL_UPLOAD, &a, NULL);
	}
	r->uploads += nu;
	PQclear(ur);
	if (result == STORE_OK)
		result = pg_count(st, Q_LIVE_BYTES, NULL, &r->bytes_after, 0);
	/* a dry run reports, then rolls everything back */
	int kept = pg_end(st, o->dry_run && result == STORE_OK ? STORE_ECONFLICT : result);
	if (!o->dry_run)
		result = kept;
	/* outside the transaction: the freed rows' space is reused by later writes */
	if (result == STORE_OK && !o->dry_run && (r->jobs || r->batches || r->uploads))
		pg_simple(st->conn, "VACUUM results, jobs, batch_jobs, batches, owners, uploads,"
				    " upload_chunks");
	pthread_mutex_unlock(&st->lock);
	return result;
}

static const store_ops store_pg_ops = {
	.name = "postgresql",
	.close = pg_close,
	.job_submit = pg_job_submit,
	.job_find_by_key = pg_job_find_by_key,
	.job_get = pg_job_get,
	.job_list = pg_job_list,
	.job_claim = pg_job_claim,
	.job_claim_many = pg_job_claim_many,
	.job_renew = pg_job_renew,
	.job_progress = pg_job_progress,
	.job_finish = pg_job_finish,
	.job_finish_many = pg_job_finish_many,
	.job_set_error_path = pg_job_set_error_path,
	.job_requeue = pg_job_requeue,
	.job_cancel = pg_job_cancel,
	.requeue_expired = pg_requeue_expired,
	.requeue_orphans = pg_requeue_orphans,
	.result_get = pg_result_get,
	.counts = pg_counts,
	.batch_submit = pg_batch_submit,
	.batch_get = pg_batch_get,
	.batch_cancel = pg_batch_cancel,
	.batch_list = pg_batch_list,
	.key_create = pg_key_create,
	.key_revoke = pg_key_revoke,
	.key_lookup = pg_key_lookup,
	.key_list = pg_key_list,
	.count_active_by = pg_count_active_by,
	.job_set_submitter = pg_job_set_submitter,
	.backup = pg_backup,
	.integrity = pg_integrity,
	.size = pg_size,
	.owner_add = pg_owner_add,
	.owner_check = pg_owner_check,
	.key_usage = pg_key_usage,
	.key_set_budget = pg_key_set_budget,
	.prune = pg_prune,
	.live_bytes = pg_live_bytes,
	.upload_referenced = pg_upload_referenced,
	.upload_put = pg_upload_put,
	.upload_get = pg_upload_get,
	.upload_exists = pg_upload_exists,
	.rate_take = pg_rate_take,
	.set_listener = pg_set_listener,
};

#endif
