/* server/limits.h: every limit of the service layer in one place, each with why it is what
 * it is (api/ and engine/ keep their own). The config file may change the SRV_DEF_* ones. */
/* The Makefile puts -Iserver on every compile, so <limits.h> anywhere finds this file
 * first: pass the system header through so it stays a superset of it. */
#include_next <limits.h>

#ifndef SRV_LIMITS_H
#define SRV_LIMITS_H

/* ---- HTTP ---------------------------------------------------------------------------- */
/* A job request is a model of a few dozen sections plus params: 1 MiB is 100x the largest
 * realistic one, and caps what a client can make the server hold per connection. */
#define SRV_MAX_JSON_BODY (1u << 20)
/* Sensor logs: a day of 1 kHz, 8-channel data in CSV is ~600 MB; 256 MiB keeps a disk from
 * filling with one request while allowing hours of high-rate logs (config: upload_max). */
#define SRV_DEF_UPLOAD_MAX (256ull << 20)
/* Hard ceiling for upload_max in the config file: beyond this, logs belong in batches. */
#define SRV_MAX_UPLOAD_MAX (4ull << 30)
/* Bytes per row of an upload in a shared (PostgreSQL) store: the one buffer an upload is
 * streamed through (memory stays flat for any size), far under the 1 GB field cap, and
 * few enough rows (200 for 200 MB) that fetching them costs round trips of microseconds. */
#define SRV_UPLOAD_CHUNK (1u << 20)
/* Bytes of a chunked over-cap upload drained (not stored) to send a clean 413 before the
 * connection is dropped instead. */
#define SRV_MAX_DRAIN (4u << 20)
/* MHD threads: connections are cheap (no solving on them, DESIGN 4), 4 threads keep a few
 * slow clients from stalling everyone on a 2-core box. */
#define SRV_HTTP_THREADS 4
/* Concurrent connections in total: bounded by file descriptors and per-connection memory
 * (MHD keeps a 32 KiB pool each: 1024 are 32 MiB); past it the slowest connection still
 * sending its head is closed for the new one, or the new one gets 503 (guard.c). 1024
 * leaves room for 300 slowloris connections plus every waiting client of a busy site. */
#define SRV_DEF_CONNECTION_LIMIT 1024
/* Connections MHD itself accepts past connection_limit, so that drilldyn (not MHD's reset)
 * answers the ones over the limit: the first half of it is accepted while the sweep closes
 * the slowest heads, the second half is answered 503 (a burst of this many new connections
 * within SRV_EVICT_MIN_AGE_S is still answered, not reset). */
#define SRV_CONN_SPARE 64
/* Connections from one client address that are still sending a request (head or body; a
 * suspended ?wait and an answer being written do not count): a runaway script must not
 * starve the others. Past it 503 too_many_connections with Retry-After. */
#define SRV_DEF_PER_IP_LIMIT 32
/* Seconds of silence before MHD drops a connection (a client that stops reading). */
#define SRV_DEF_CONNECTION_TIMEOUT 30
/* Seconds a request's head may take, from the connection's start or the end of the
 * previous answer (an idle keep-alive connection is waiting for a head too): a real client
 * sends its head in one packet; 10 s is many round trips of the slowest mobile link, and
 * what a slowloris client can hold a slot for (config: header_timeout). */
#define SRV_DEF_HEADER_TIMEOUT 10
/* Seconds a request's body may take in all (config: body_timeout): the largest upload
 * (256 MiB) at 1 MB/s takes ~270 s; 600 s leaves twice that. */
#define SRV_DEF_BODY_TIMEOUT 600
/* Bytes a second a body must average once SRV_BODY_GRACE_S have passed (config:
 * body_min_rate): 1 KiB/s is a 1990s modem; below it a client only holds a slot. */
#define SRV_DEF_BODY_MIN_RATE 1024
/* Seconds of a body before the minimum rate applies: TCP slow start and a client that
 * writes its head and body separately. */
#define SRV_BODY_GRACE_S 5.0
/* How often the guard's sweep looks at the deadlines: a deadline is enforced at most this
 * late (seconds). */
#define SRV_GUARD_TICK_S 0.2
/* A connection is only closed to make room for a new one when its head has taken this
 * long (seconds): a real client's head arrives in milliseconds. */
#define SRV_EVICT_MIN_AGE_S 0.5
/* Seconds a connection refused with a 503 written at accept is kept open for the client to
 * read it before it is closed. */
#define SRV_REFUSED_LINGER_S 1.0
/* Suspended ?wait requests in total and per client address (config: wait_limit,
 * wait_per_ip_limit): a wait holds a connection (an fd and MHD's pool) but no thread;
 * half of connection_limit in total leaves the other half for everything else, and 32 a
 * client is a dashboard with many tabs. Past either: 503 too_many_waits. */
#define SRV_DEF_WAIT_LIMIT 512
#define SRV_DEF_WAIT_PER_IP_LIMIT 32
/* Client addresses the guard keeps counters for (connections, waits, failed keys); past
 * it an address is not counted per address (the total limits still hold). */
#define SRV_MAX_ADDRS 4096
/* Entries of trusted_proxies (addresses or CIDR blocks of reverse proxies). */
#define SRV_MAX_PROXIES 16
/* Addresses of X-Forwarded-For looked at, from the right (each proxy appends one). */
#define SRV_MAX_XFF_HOPS 16
/* ?wait=S holds a connection at most this long: proxies commonly time out at 60 s. */
#define SRV_MAX_WAIT_S 60
/* Length of a request path we route; longer ones are 404 without more work. */
#define SRV_MAX_PATH 256

/* ---- Jobs ---------------------------------------------------------------------------- */
/* Queued jobs: beyond this the backlog cannot finish in reasonable time; POST says 503. */
#define SRV_DEF_QUEUE_MAX 1000
/* Wall-clock seconds a job may run (its worker is killed past it plus a grace). */
#define SRV_DEF_JOB_TIME_LIMIT 300
#define SRV_MAX_WORKER_INPUT (64u << 20) /* a job process's canonical request: past any accepted body */
/* Grace the parent gives the child past its own deadline to report "timeout" itself. */
#define SRV_JOB_KILL_GRACE_S 2
/* Address space of a worker child: the largest kinds need a few hundred MB; 4 GiB stops a
 * runaway allocation before the OOM killer picks the server (config: job_memory_max). */
#define SRV_DEF_JOB_MEMORY_MAX (4ull << 30)
/* Jobs one persistent worker process runs before it is replaced (config: worker_max_jobs):
 * a slow leak in a kind or a library (heap fragmentation, a cache that only grows) is
 * bounded by it, while the ~20 ms start of a process is spread over 10 000 jobs. */
#define SRV_DEF_WORKER_MAX_JOBS 10000
#define SRV_MAX_WORKER_JOBS 100000000
/* Resident memory past which a worker is replaced after its job (config: worker_max_rss):
 * a finished job should give its memory back; 1 GiB left resident means it did not, and
 * the next job should not start with that much of the machine taken. */
#define SRV_DEF_WORKER_MAX_RSS (1ull << 30)
/* Jobs a worker thread claims at once (one store transaction): only while its recent jobs
 * are short (SRV_CLAIM_GROUP_S of work in the group), so an interactive job queued behind
 * a group waits a few ms at most (fair scheduling, issue 12). */
#define SRV_MAX_CLAIM_GROUP 16
#define SRV_CLAIM_GROUP_S 0.002
/* Finished jobs committed in one transaction at most (group commit): one fsync for all;
 * the cap bounds the time the store lock is held by one commit. */
#define SRV_MAX_COMMIT_GROUP 256
/* Attempts per job: a crash or timeout is retried once (it may have been the machine),
 * then the job fails with the reason. */
#define SRV_MAX_ATTEMPTS 2
/* Lease of a running job: renewed every SRV_LEASE_S/3 by its worker; an expired lease
 * means the worker is gone and the job is re-queued. */
#define SRV_LEASE_S 30
/* How often the expired-lease sweep runs. */
#define SRV_SWEEP_S 5
/* Worker threads: more than this is more processes than cores on any machine we target. */
#define SRV_MAX_WORKERS 64
/* Seconds SIGTERM waits for running jobs to finish before returning them to the queue. */
#define SRV_DEF_DRAIN_S 10
/* Progress writes to the store per job: at most one per this many seconds (cheap, but a
 * job reporting every iteration would otherwise hammer the database). */
#define SRV_PROGRESS_PERIOD_S 0.5
/* Result JSON a child may send back: a few thousand modes with shapes stay below this. */
#define SRV_MAX_RESULT (64u << 20)
/* Bytes of result answers kept in memory for GET .../result (result_cache.c, an LRU by job
 * id): a modal result is 10-100 KB, so 64 MiB holds the hot results of a busy site (the
 * dashboard polls a few, a batch's summary reads hundreds) for a small part of its memory. */
#define SRV_RESULT_CACHE_BYTES (64u << 20)
/* A larger result is read from the store each time: one tens-of-MB time series must not
 * evict hundreds of small hot results (a tenth of the cache). */
#define SRV_RESULT_CACHE_MAX_ENTRY (SRV_RESULT_CACHE_BYTES / 8)
/* A result answered in JSON is thinned past this size (decimate.c; ?full=1 and ?format=csv
 * give every sample): 4 MiB is a few hundred thousand numbers, past what a chart or a person
 * reads, and a 10^6-sample surface identification (40 MB) would otherwise be 40 MB a GET. */
#define SRV_RESULT_JSON_FULL_MAX (4u << 20)
/* Points a thinned series keeps at most: 20 000 are more than a 4K screen's pixels across. */
#define SRV_RESULT_SERIES_POINTS 20000
/* Cached result bodies kept as memory files (memfd) and sent with sendfile: only those of at
 * least 16 KiB (below it the copy costs less than the file), and at most 256 of them, so the
 * cache takes a few descriptors of the process's limit (1024 by default), never the ones
 * connections and the database need; the others are kept as buffers. */
#define SRV_RESULT_CACHE_FD_MIN (16u << 10)
#define SRV_RESULT_CACHE_FDS 256
/* Hash buckets of the result cache: ~the entries 64 MiB of small results make. */
#define SRV_RESULT_CACHE_BUCKETS 4096
/* An ETag: quotes, a job id (39), the api version string and the variant. */
#define SRV_MAX_ETAG 192

/* ---- Batches ------------------------------------------------------------------------- */
/* Cases in one batch: a field sweep of 10 000 cases must go in one request (DESIGN task). */
#define SRV_MAX_BATCH_CASES 10000
/* A batch body: 10 000 cases of a ~1 KB request as a jobs array is ~10 MB; 32 MiB leaves
 * room for larger models while a sweep over a base request stays tiny. Separate from the
 * single-job limit so that one never grows to fit the other. */
#define SRV_MAX_BATCH_BODY (32u << 20)
/* Nesting of a batch body: a job request's own limit (api/, 32) plus the batch's levels. */
#define SRV_MAX_BATCH_DEPTH 34
/* Columns of a sweep: each is one varied input; 64 is beyond any sensible study. */
#define SRV_MAX_SWEEP_COLUMNS 64
/* A batch's label, as api/ limits a job's. */
#define SRV_MAX_LABEL_CHARS 200
/* Queued batch jobs at most (config: batch_queue_max): ten full batches. Counted apart from
 * queue_max so a big batch never makes single jobs 503. */
#define SRV_DEF_BATCH_QUEUE_MAX 100000
/* Estimated cost (s on one core) above which a job is refused 422 too_costly (config:
 * job_cost_max); api/ refuses past 600 s whatever this says. */
#define SRV_DEF_JOB_COST_MAX 600.0

/* ---- Access control ---------------------------------------------------------------- */
/* Origins in cors_origins, and the length of one ("https://host:port"). */
#define SRV_MAX_CORS 16
#define SRV_MAX_ORIGIN 256
/* Default requests per minute per API key (config: key_rate_per_min; a key may carry its
 * own): 10 a second sustained is far beyond a person and a polite script. */
#define SRV_DEF_KEY_RATE 600
/* Default queued + running single jobs per key (config: key_max_active): batches are the
 * way to queue more. */
#define SRV_DEF_KEY_MAX_ACTIVE 100
/* Keys whose rate buckets are kept in memory; past it the oldest bucket is reused. */
#define SRV_MAX_RATE_BUCKETS 1024
/* Length of an Authorization header value we look at. */
#define SRV_MAX_KEY_CHARS 128
/* Failed API keys (missing, unknown, revoked) from one client address within
 * SRV_AUTH_FAIL_WINDOW_S, past which every request of it that needs a key is 429
 * auth_throttled until the window ends: a person mistypes a key a few times and a script
 * with a revoked key retries a few times a minute; 20 a minute stops guessing and keeps a
 * flood of 401s (150 000 in 20 s were measured) from costing a key lookup each. */
#define SRV_AUTH_FAIL_MAX 20
#define SRV_AUTH_FAIL_WINDOW_S 60
/* Largest rate_per_min and max_active of a key (POST /api/v1/keys; 422 past them): the
 * config file's own ceilings for key_rate_per_min and key_max_active. */
#define SRV_MAX_KEY_RATE 1000000
#define SRV_MAX_KEY_ACTIVE 10000000
/* Default per-key budget of estimated run time queued + running, in s (config:
 * key_cost_budget; a key may carry its own): 8 worker-hours, a working day of a two-core
 * node, so one key cannot fill the queue with 10 000 jobs of 600 s (1 700 worker-hours)
 * while a normal sweep of a few thousand cheap cases fits. 0 turns it off. */
#define SRV_DEF_KEY_COST_BUDGET 28800
/* Default per-key budget of batch cases queued + running (config: key_batch_cases_max):
 * the server-wide batch_queue_max is 100 000; one key gets a fifth of it. */
#define SRV_DEF_KEY_BATCH_CASES 20000
/* Ceilings of both (config and POST /api/v1/keys; 422 past them): a year of a 100-core
 * cluster, and the batch queue's own ceiling. */
#define SRV_MAX_KEY_COST_BUDGET 3153600000LL
#define SRV_MAX_KEY_BATCH_CASES 100000000LL

/* ---- Retention (prune.c) ------------------------------------------------------------ */
/* Default days a finished job (and an unused upload) is kept (config: retain_days): 0, for
 * ever, as before retention existed, so an upgrade never deletes an operator's history on
 * its first start; deploy/drilldyn.conf.example sets 90 (64k jobs took 330 MB unpruned). */
#define SRV_DEF_RETAIN_DAYS 0
#define SRV_MAX_RETAIN_DAYS 36500
/* Seconds between the server's prunes (and one at start): jobs age by days, so hourly is
 * fine-grained, and a prune of a day's jobs takes well under a second. */
#define SRV_PRUNE_INTERVAL_S 3600

/* ---- Listing ------------------------------------------------------------------------- */
/* Default and largest page of GET /api/v1/jobs. */
#define SRV_LIST_DEFAULT 50
#define SRV_LIST_MAX 500

/* ---- Files --------------------------------------------------------------------------- */
/* A static file of the dashboard (they are loaded at start). */
#define SRV_MAX_STATIC_FILE (2u << 20)
/* The dashboard's folder is read whole at start (server/static.c): its pages, ES modules and
 * vendored chart library are a few dozen files two folders deep (static/js/, static/vendor/);
 * the caps keep a mistaken static = / from loading a disk into memory. */
#define SRV_MAX_STATIC_FILES 128
#define SRV_MAX_STATIC_DEPTH 2
#define SRV_MAX_STATIC_NAME 128
/* A config file line and the whole file. */
#define SRV_MAX_CONFIG_LINE 1024
#define SRV_MAX_CONFIG_LINES 1000
/* Paths under the data directory. */
#define SRV_MAX_FSPATH 4096
/* A libpq connection URI: host lists and a few parameters fit in a line of a config file. */
#define SRV_MAX_STORE_URL 1024

#endif
