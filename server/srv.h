/* server/srv.h: the service layer's modules as main.c and each other see them: the
 * configuration, logging, the HTTP-status table, job waiters, workers and the HTTP daemon.
 * Only server/ includes this header (and only server/ sees microhttpd and sqlite3). */
#ifndef SRV_H
#define SRV_H

#include <stddef.h>

#include "limits.h"
#include "store.h"
#include "api.h"

/* ---- Configuration (config.c) ------------------------------------------------------ */
typedef struct {
	char listen_host[256];
	int listen_port; /* 0: any free port */
	char data_dir[SRV_MAX_FSPATH];
	char store_url[SRV_MAX_STORE_URL]; /* "" or "sqlite": embedded; postgresql://... shared */
	char static_dir[SRV_MAX_FSPATH]; /* "" : ./static, else <binary dir>/../static */
	int workers;
	int connection_limit;
	int per_ip_limit;
	int connection_timeout_s;
	int queue_max;
	int job_time_limit_s;
	unsigned long long upload_max;
	unsigned long long job_memory_max;
	int drain_s;
	int worker_max_jobs;                 /* jobs a worker process runs before it is recycled */
	unsigned long long worker_max_rss;   /* resident bytes past which it is recycled */
	long long batch_queue_max;
	double job_cost_max;
	int auth;                /* SRV_AUTH_AUTO, _ON, _OFF */
	int key_rate_per_min;    /* default per-key rate, 0: unlimited */
	int key_max_active;      /* default per-key queued+running jobs, 0: unlimited */
	long long key_cost_budget;     /* default per-key s of estimated cost queued, 0: none */
	long long key_batch_cases_max; /* default per-key batch cases queued, 0: none */
	int retain_days;               /* finished jobs and unused uploads kept, 0: for ever */
	unsigned long long retain_max_bytes; /* live store bytes past which the oldest go, 0 */
	char cors_origins[SRV_MAX_CORS][SRV_MAX_ORIGIN]; /* allowed Origin values; none: off */
	int ncors;
	/* connection hygiene (http guard.c) */
	int header_timeout_s, body_timeout_s, body_min_rate;
	int wait_limit, wait_per_ip_limit;
	struct {
		int family;             /* AF_INET or AF_INET6 */
		unsigned char addr[16]; /* network byte order */
		int bits;               /* prefix length */
	} trusted_proxies[SRV_MAX_PROXIES]; /* peers whose X-Forwarded-For is believed */
	int nproxies;
} srv_config;

enum { SRV_AUTH_AUTO, SRV_AUTH_ON, SRV_AUTH_OFF };

/* Built-in defaults (DESIGN 4.1): 127.0.0.1:8080, ./var, one worker per core. */
void srv_config_defaults(srv_config *c);
/* Applies the command line over c: defaults, then the --config file, then the other
 * options (command line wins). Returns 0, 1 when --help was printed, or -1 with a
 * sentence in err. */
int srv_config_from_args(srv_config *c, int argc, char **argv, char *err, size_t errlen);
/* Sets one option of the configuration file (key as there, '-' for '_' allowed) to v. 0 or
 * -1 with err. */
int srv_config_set(srv_config *c, const char *key, const char *v, char *err, size_t errlen);
/* Reads "key = value" lines (# comments, blank lines) over c. 0 or -1 with err. */
int srv_config_load(srv_config *c, const char *path, char *err, size_t errlen);

/* ---- Logging (log.c): one line per event to stderr, key=value ------------------------ */
/* event: "request", "job", "server"...; fmt: the rest of the line ("method=GET ..."). */
void srv_log(const char *event, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* Wall clock ms since the epoch; CLOCK_MONOTONIC seconds. */
long long srv_now_ms(void);
double srv_mono(void);
/* ISO-8601 UTC with milliseconds into buf ("2026-12-12T12:00:20.123Z"). */
void srv_iso8601(long long ms, char *buf, size_t cap);

/* ---- Error codes to HTTP statuses (status.c): the one table ------------------------ */
/* The HTTP status for an error code from api/, the store or the server: the only source of
 * the statuses the server sends (500, and a warning logged, for a code not in the table). */
int srv_http_status(const char *code);
/* Fills err for a store status (code and HTTP status from the same table). */
void srv_store_error(api_error *err, int status, const char *what);
/* Fills err for a server-side error code with its HTTP status from the table. */
void srv_error(api_error *err, const char *code, const char *path, const char *fmt, ...)
	__attribute__((format(printf, 4, 5)));

/* ---- Waiters (waiters.c): ?wait=S connections suspended until their job ends --------- */
typedef struct srv_waiters srv_waiters;
struct MHD_Connection;
int srv_waiters_alloc(srv_waiters **out);
/* Resumes every waiter (the daemon is stopping) and frees. */
void srv_waiters_free(srv_waiters *w);
/* A job changed to a final state: resume the connections waiting for it. Thread-safe. */
void srv_waiters_notify(srv_waiters *w, const char *job_id);
/* Registers a connection waiting for job_id until deadline (srv_mono seconds) and
 * suspends it, unless is_final(ctx) says -- under the waiters' lock -- that the job has
 * already ended; returns 1 when suspended, 0 when the caller must answer now.
 * slot: caller-owned storage for the entry, valid until the connection is resumed. */
typedef struct srv_waiter {
	struct srv_waiter *next;
	struct MHD_Connection *conn;
	char job_id[40];
	double deadline;
} srv_waiter;
int srv_waiters_suspend(srv_waiters *w, srv_waiter *slot, struct MHD_Connection *conn,
			const char *job_id, double deadline, int (*is_final)(void *), void *ctx);
/* Resumes every waiter now and refuses new ones (shutdown). */
void srv_waiters_resume_all(srv_waiters *w);

/* ---- Workers (worker.c): a pool of persistent job processes ------------------------- */
typedef struct srv_workers srv_workers;
/* Starts cfg->workers slot threads, each claiming jobs from st under lease owner owner and
 * running them one after another on its own job process, and the committer thread that
 * stores their outcomes in groups.
 * Borrows st, cfg and waiters until srv_workers_stop. */
int srv_workers_start(srv_workers **out, store *st, const srv_config *cfg, const char *owner,
		      srv_waiters *waiters);
/* A job was queued: wake an idle worker. */
void srv_workers_wake(srv_workers *ws);
/* Kills the worker process running job_id, if any here (the store has it cancelled
 * already); the slot replaces it. */
void srv_workers_cancel(srv_workers *ws, const char *job_id);
/* Jobs running now. */
int srv_workers_running(const srv_workers *ws);
/* Stops claiming, waits up to drain_s for running jobs, kills and re-queues the rest,
 * joins and frees. */
void srv_workers_stop(srv_workers *ws, int drain_s);

/* ---- HTTP (http.c) ------------------------------------------------------------------- */
typedef struct srv_http srv_http;
/* Starts the daemon on cfg's address; *port receives the bound port. Borrows everything. */
int srv_http_start(srv_http **out, const srv_config *cfg, store *st, srv_workers *ws,
		   srv_waiters *waiters, int *port, char *err, size_t errlen);
/* New jobs are refused with 503 from now on (shutdown has begun). */
void srv_http_drain(srv_http *h);
/* Stops the daemon (resuming waiters first) and frees. */
void srv_http_stop(srv_http *h);

/* ---- Batches (batch.c) ----------------------------------------------------------------- */
/* Parses a POST /api/v1/batches body (len bytes), validates every case and submits the
 * batch in one transaction. Returns 0 with the new batch id and the counts, or -1 with
 * *err (the path points into the body: jobs[3].model..., or sweep_csv). */
/* ---- Tenancy and budgets (tenancy.c) -------------------------------------------------- */
/* Who asks, for the owner rules and the per-key budgets (issue 19). */
typedef struct {
	const char *key_id;    /* the request's key (it owns what it makes); NULL: auth off */
	const char *filter;    /* NULL: sees everything (auth off, admin); else key_id */
	long long cost_budget; /* s of estimated cost queued + running; 0: no budget */
	long long cases_max;   /* batch cases queued + running; 0: no budget */
	/* set when a budget refuses: its config name, its value, what is used and asked */
	const char *over;
	double limit, used, asked;
} srv_tenant;
/* 0 when t's queued + running usage in the store (every node's, on a shared store) plus
 * cost_s and cases stays within its budgets (t->key_id NULL: no budget). Else -1 with err
 * (429 budget_exceeded naming the budget) and t->over..asked set, or with err a store
 * error (t->over NULL). */
int srv_budget_check(store *st, srv_tenant *t, double cost_s, long long cases, api_error *err);
/* 0 when t may use the upload that canonical names (params.upload), or it names none;
 * -1 with err exactly as for an upload that does not exist (no existence leak). */
int srv_tenant_upload(store *st, const srv_tenant *t, const char *canonical, api_error *err);
/* Removes what the retention policy of cfg says has expired (store_prune, then the
 * upload files under uploads_dir no job names, older than retain_days). each (may be NULL)
 * hears every removal; *removed counts them. dry_run: report only. 0, or -1 with err. */
int srv_prune(store *st, const srv_config *cfg, const char *uploads_dir, int dry_run,
	      void (*each)(void *ctx, const char *what, const char *id), void *ctx,
	      long long *removed, char *err, size_t errlen);

/* The server's prune (prune.c): one at start, then every SRV_PRUNE_INTERVAL_S, on its own
 * thread; stop waits for a running prune. cfg must outlive the pruner. */
typedef struct srv_pruner srv_pruner;
int srv_pruner_start(srv_pruner **out, store *st, const srv_config *cfg);
void srv_pruner_stop(srv_pruner *pr); /* NULL is allowed */
/* What this process's prunes removed: 0 jobs, 1 batches, 2 uploads (a metrics counter). */
unsigned long long srv_pruned_total(int what);
/* `drilldyn prune ...` (argv[1] is "prune"): exit status 0, 1 on failure, 2 usage. */
int srv_prune_main(int argc, char **argv);

/* t (NULL: no tenancy) owns the batch and pays its budgets. */
int srv_batch_submit(store *st, const srv_config *cfg, srv_tenant *t, const char *body, size_t len,
		     char id[40], int *n_cases, int *n_new, int *n_cached, api_error *err);
/* The batch as JSON (csv = 0) or its summary table as CSV (csv = 1): *out new string,
 * caller frees. -1 with *err (404 when no such batch). */
int srv_batch_render(store *st, const char *id, int csv, char **out, api_error *err);
/* The headline numbers of a result for the batch summary (per-kind table in batch.c):
 * new JSON object text, or NULL. */
char *srv_headline(const char *kind, const char *result_json);

/* ---- Operator subcommands and keys (admin.c) --------------------------------------------- */
/* build/drilldyn keys|backup|check ...: returns the exit status. */
int srv_admin_main(int argc, char **argv);
/* hex SHA-256 of an API key (what the store keeps). */
void srv_key_hash(const char *key, char hex[65]);
/* Creates a key with role (read, submit, admin), label (may be NULL), its own rate and
 * max_active (0: the server's defaults). key receives the key (shown once), id its public
 * id. 0 or -1. */
int srv_key_new(store *st, const char *role, const char *label, int rate, int max_active,
		char key[128], char id[24]);
/* 1 read, 2 submit, 3 admin, 0 unknown. */
int srv_role_rank(const char *role);

/* ---- Uploads in a shared store (upload_fetch.c) -------------------------------------- */
/* With a shared store, makes the upload the canonical request names (params.upload), if
 * any, a verified local file in uploads_dir (store_upload_fetch). STORE_OK also when the
 * store is embedded or the request names no upload; STORE_ENOTFOUND when the store has no
 * such upload; another status when it cannot be fetched now. Thread-safe. */
int srv_upload_ensure(store *st, const char *canonical, const char *uploads_dir);

/* ---- Static files (static.c) ---------------------------------------------------------- */
typedef struct {
	const char *url;          /* "/", "/app.js", "/js/units.js" */
	const char *file;         /* "index.html", "js/units.js" */
	const char *content_type; /* "text/html; charset=utf-8" */
	char *data;               /* loaded at start; NULL when missing */
	size_t len;
} srv_static_file;
/* Loads every dashboard file of dir and its subfolders (static.c: known types, plain names,
 * capped in limits.h). Missing files are 404; if one the dashboard needs is missing, one
 * warning line says the dashboard is incomplete. */
void srv_static_load(const char *dir);
/* 1 when every dashboard file (pages and the vendored chart library) was loaded, else 0:
 * /api/v1/health reports it as "static": "ok" | "incomplete". */
int srv_static_complete(void);
/* The file for an exact URL path, or NULL: nothing outside the files loaded at start. */
const srv_static_file *srv_static_find(const char *url);

/* The job process (build/drilldyn --job-worker UPLOADS LIMIT), exec'd once per worker: runs
 * the canonical requests it reads on stdin one after another, writing progress and results
 * on fd 3 (protocol in worker.c). */
int srv_worker_exec_main(int argc, char **argv);

#endif
