/* server/worker.c: worker threads that claim jobs from the store and run each one in a
 * forked child process (DESIGN 4): a crash, a runaway allocation or a job past its time
 * limit kills only the child; the parent thread holds the job's lease, stores the outcome
 * and retries a crashed job once.
 *
 * Child -> parent protocol on a pipe: messages of one type byte, a uint32 length (host
 * order: same machine) and the payload: 'P' progress (a double), 'R' result JSON, 'E' an
 * error (code, NUL, message). The child never touches the store. */
#include "srv.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

/* poll period of a parent thread while its child runs (s): the latency of a cancel that
 * arrives by lease loss and of drain deadlines. */
#define WORKER_POLL_MS 200
/* How long an idle worker sleeps when nothing wakes it (s): bounds the latency of jobs
 * re-queued by the sweep. */
#define WORKER_IDLE_S 1.0

typedef struct {
	struct srv_workers *ws;
	int index;
	pthread_t thread;
	char job_id[40];
	pid_t pid;  /* the child running job_id, 0 when none; changed under ws->lock */
	int cancel; /* set by srv_workers_cancel */
} worker_slot;

struct srv_workers {
	char **envp; /* the environment of job processes: ours plus one BLAS thread */
	store *st;
	const srv_config *cfg;
	srv_waiters *waiters;
	char owner[128];
	char uploads_dir[SRV_MAX_FSPATH + 16];
	pthread_mutex_t lock;
	pthread_cond_t cond;
	unsigned long wake_seq;
	int stopping;
	double drain_deadline; /* srv_mono(); 0 until stopping */
	int running;
	int nslots;
	worker_slot *slots;
	pthread_t sweeper;
	int sweeper_started;
};

/* ---- The child ----------------------------------------------------------------------- */

static volatile int child_cancel; /* the child's own cancel flag (SIGUSR1) */

static void child_on_usr1(int sig)
{
	(void)sig;
	child_cancel = 1;
}

static int write_all(int fd, const void *buf, size_t len)
{
	const char *p = buf;
	while (len > 0) {
		ssize_t n = write(fd, p, len);
		if (n < 0 && errno == EINTR)
			continue;
		if (n <= 0)
			return -1;
		p += n;
		len -= (size_t)n;
	}
	return 0;
}

static int child_send(int fd, char type, const void *a, size_t alen, const void *b, size_t blen)
{
	unsigned char hdr[5];
	uint32_t len = (uint32_t)(alen + blen);
	hdr[0] = (unsigned char)type;
	memcpy(hdr + 1, &len, 4);
	if (write_all(fd, hdr, sizeof hdr) != 0 || (alen && write_all(fd, a, alen) != 0) ||
	    (blen && write_all(fd, b, blen) != 0))
		return -1;
	return 0;
}

typedef struct {
	int fd;
	double last_t, last_p;
} child_progress_ctx;

static void child_progress(void *ctx, double fraction)
{
	child_progress_ctx *c = ctx;
	double now = srv_mono();
	/* the parent stores at most every SRV_PROGRESS_PERIOD_S; sending more is waste */
	if (fraction < 1 && now - c->last_t < 0.1 && fraction - c->last_p < 0.05)
		return;
	c->last_t = now;
	c->last_p = fraction;
	child_send(c->fd, 'P', &fraction, sizeof fraction, NULL, 0);
}

/* The job itself, in a fresh process image (execve of this binary with --job-worker):
 * nothing of the server's threads, locks or allocator state crosses into it, so no lock
 * held by another server thread at fork time can hang a job. Reads the canonical request
 * on stdin, writes its messages on fd 3. Returns the process exit status. */
int srv_worker_exec_main(int argc, char **argv)
{
	struct sigaction sa;
	api_error err;
	char *result = NULL, *canonical = NULL;
	size_t len = 0, cap = 0;
	const int wfd = 3;

	if (argc < 4)
		return 2;
	memset(&sa, 0, sizeof sa);
	sa.sa_handler = child_on_usr1;
	sigaction(SIGUSR1, &sa, NULL);
	const char *uploads_dir = argv[2];
	double limit = strtod(argv[3], NULL);
	/* the canonical request, at most the largest request body the server accepts */
	for (;;) {
		if (len + 65536 + 1 > cap) {
			if (cap >= SRV_MAX_WORKER_INPUT)
				_exit(114);
			cap = cap ? 2 * cap : 1 << 20;
			char *p = realloc(canonical, cap);
			if (!p)
				_exit(115);
			canonical = p;
		}
		ssize_t n = read(STDIN_FILENO, canonical + len, cap - len - 1);
		if (n < 0 && errno == EINTR)
			continue;
		if (n < 0)
			_exit(116);
		if (n == 0)
			break;
		len += (size_t)n;
	}
	canonical[len] = 0;
	child_progress_ctx pc = {wfd, 0, 0};
	eng_control ctl = {
	    .cancel = &child_cancel,
	    .deadline = srv_mono() + limit,
	    .progress = child_progress,
	    .progress_ctx = &pc,
	};
	memset(&err, 0, sizeof err);
	if (api_job_run(canonical, uploads_dir, &ctl, &result, &err) == 0 && result) {
		if (child_send(wfd, 'R', result, strlen(result), NULL, 0) != 0)
			_exit(112);
	} else {
		if (!err.code[0])
			snprintf(err.code, sizeof err.code, "%s", "engine_error");
		/* code NUL message NUL path: the parent's message read stops at the NUL */
		char mp[sizeof err.message + sizeof err.path + 1];
		size_t ml = strlen(err.message), pl = strlen(err.path);
		memcpy(mp, err.message, ml + 1);
		memcpy(mp + ml + 1, err.path, pl);
		if (child_send(wfd, 'E', err.code, strlen(err.code) + 1, mp, ml + 1 + pl) != 0)
			_exit(112);
	}
	_exit(0);
}

/* In the forked child, before execve: only async-signal-safe calls from here on (the
 * server is multi-threaded). argv and envp were built by the parent before fork. */
static void child_exec(const srv_config *cfg, int rfd, int wfd, pid_t parent, char *const *argv,
		       char *const *envp)
{
	struct sigaction sa;
	sigset_t none;

	/* die with the server: a child never outlives the parent that holds its lease */
	prctl(PR_SET_PDEATHSIG, SIGKILL);
	if (getppid() != parent)
		_exit(111);
	/* SIGTERM/SIGINT go to the server, which drains; the child ignores them (a terminal's
	 * ^C reaches the whole process group); ignored signals stay ignored across execve */
	memset(&sa, 0, sizeof sa);
	sa.sa_handler = SIG_IGN;
	sigaction(SIGTERM, &sa, NULL);
	sigaction(SIGINT, &sa, NULL);
	sigaction(SIGHUP, &sa, NULL);
	sigaction(SIGPIPE, &sa, NULL);
	sigemptyset(&none);
	sigprocmask(SIG_SETMASK, &none, NULL);
	/* stdin: the request; fd 3: the reply pipe; nothing else of the server (listening
	 * socket, database, lock file, a sibling's pipe whose write end would hide that
	 * sibling's exit from its parent thread) */
	if (wfd == STDIN_FILENO || rfd == 3) {
		int t = fcntl(wfd, F_DUPFD, 10), u = fcntl(rfd, F_DUPFD, 10);
		if (t < 0 || u < 0)
			_exit(117);
		wfd = t;
		rfd = u;
	}
	if (dup2(rfd, STDIN_FILENO) < 0 || dup2(wfd, 3) < 0)
		_exit(117);
	if (close_range(4, ~0u, 0) != 0) {
		long maxfd = sysconf(_SC_OPEN_MAX); /* kernels before 5.9: one by one */
		for (long fd = 4; fd < (maxfd > 0 ? maxfd : 65536); fd++)
			close((int)fd);
	}
#ifndef __SANITIZE_ADDRESS__ /* ASan reserves terabytes of shadow address space */
	struct rlimit as = {(rlim_t)cfg->job_memory_max, (rlim_t)cfg->job_memory_max};
	setrlimit(RLIMIT_AS, &as);
#endif
	rlim_t cpu = (rlim_t)cfg->job_time_limit_s + SRV_JOB_KILL_GRACE_S;
	struct rlimit rc = {cpu, cpu + 1};
	setrlimit(RLIMIT_CPU, &rc);
	execve("/proc/self/exe", argv, envp);
	_exit(113);
}

/* ---- The parent thread ----------------------------------------------------------------- */

typedef struct {
	char *buf;
	size_t len, cap;
	double progress;
	double last_progress_t;
	char *result; /* 'R' payload, NUL-terminated */
	char err_code[48];
	char err_message[512];
	char err_path[256];
	int got_error;
	int too_large;
} child_reply;

/* Consumes complete messages from r->buf. */
static void reply_parse(worker_slot *w, const store_job *job, child_reply *r)
{
	size_t off = 0;
	while (r->len - off >= 5) {
		uint32_t n;
		memcpy(&n, r->buf + off + 1, 4);
		if (n > SRV_MAX_RESULT) {
			r->too_large = 1;
			break;
		}
		if (r->len - off - 5 < n)
			break;
		char type = r->buf[off];
		const char *p = r->buf + off + 5;
		if (type == 'P' && n == sizeof(double)) {
			memcpy(&r->progress, p, sizeof(double));
			double now = srv_mono();
			if (now - r->last_progress_t >= SRV_PROGRESS_PERIOD_S) {
				r->last_progress_t = now;
				store_job_progress(w->ws->st, job->id, w->ws->owner, r->progress);
			}
		} else if (type == 'R' && !r->result) {
			r->result = malloc((size_t)n + 1);
			if (r->result) {
				memcpy(r->result, p, n);
				r->result[n] = '\0';
			}
		} else if (type == 'E') {
			size_t cl = strnlen(p, n);
			snprintf(r->err_code, sizeof r->err_code, "%.*s", (int)cl, p);
			if (cl < n)
				snprintf(r->err_message, sizeof r->err_message, "%.*s",
					 (int)(n - cl - 1), p + cl + 1);
			size_t ml = cl < n ? strnlen(p + cl + 1, n - cl - 1) : 0;
			if (cl + 1 + ml < n)
				snprintf(r->err_path, sizeof r->err_path, "%.*s", (int)(n - cl - ml - 2),
					 p + cl + ml + 2);
			r->got_error = 1;
		}
		off += 5 + n;
	}
	memmove(r->buf, r->buf + off, r->len - off);
	r->len -= off;
}

static int reply_read(int fd, child_reply *r)
{
	if (r->cap - r->len < 65536) {
		size_t want = r->cap ? r->cap * 2 : 131072;
		if (want > SRV_MAX_RESULT + 65536 + 5) {
			want = SRV_MAX_RESULT + 65536 + 5;
			if (want <= r->cap) {
				r->too_large = 1;
				return -1;
			}
		}
		char *nb = realloc(r->buf, want);
		if (!nb) {
			r->too_large = 1;
			return -1;
		}
		r->buf = nb;
		r->cap = want;
	}
	ssize_t n = read(fd, r->buf + r->len, r->cap - r->len);
	if (n < 0)
		return errno == EINTR || errno == EAGAIN ? 1 : -1;
	if (n == 0)
		return 0;
	r->len += (size_t)n;
	return 1;
}

static void worker_finish(worker_slot *w, const store_job *job, int state, const char *result,
			  const char *code, const char *message, double secs)
{
	srv_workers *ws = w->ws;
	char *headline = state == JOB_SUCCEEDED ? srv_headline(job->kind, result) : NULL;
	int rc = store_job_finish(ws->st, job->id, ws->owner, state, result, headline, code,
				  message);
	free(headline);
	if (rc == STORE_OK)
		srv_log("job", "id=%s kind=%s status=%s attempt=%d secs=%.3f%s%s%s%s%s", job->id,
			job->kind, store_state_name(state), job->attempts, secs,
			code ? " code=" : "", code ? code : "", message ? " reason=\"" : "",
			message ? message : "", message ? "\"" : "");
	else
		srv_log("job", "id=%s finish_failed=\"%s\"", job->id, store_strerror(rc));
	srv_waiters_notify(ws->waiters, job->id);
}

/* A crash or timeout: retry once, then fail with the reason. */
static void worker_retry_or_fail(worker_slot *w, const store_job *job, const char *code,
				 const char *reason, double secs)
{
	srv_workers *ws = w->ws;
	if (job->attempts < SRV_MAX_ATTEMPTS &&
	    store_job_requeue(ws->st, job->id, ws->owner, 1) == STORE_OK) {
		srv_log("job", "id=%s kind=%s status=queued attempt=%d retry=1 reason=\"%s\"", job->id,
			job->kind, job->attempts, reason);
		return;
	}
	worker_finish(w, job, JOB_FAILED, NULL, code, reason, secs);
}

static void worker_run(worker_slot *w, store_job *job)
{
	srv_workers *ws = w->ws;
	const srv_config *cfg = ws->cfg;
	int pfd[2] = {-1, -1};
	child_reply r;
	int timed_out = 0, lost = 0, released = 0, cancelled = 0, usr1_sent = 0;
	double t0 = srv_mono(), last_renew = t0;
	int wst = 0;
	char reason[256];

	int ifd[2] = {-1, -1};
	char limit[32];
	memset(&r, 0, sizeof r);
	if (pipe2(pfd, O_CLOEXEC) != 0 || pipe2(ifd, O_CLOEXEC) != 0) {
		srv_log("job", "id=%s pipe_failed=\"%s\"", job->id, strerror(errno));
		for (int k = 0; k < 2; k++) {
			if (pfd[k] >= 0)
				close(pfd[k]);
			if (ifd[k] >= 0)
				close(ifd[k]);
		}
		store_job_requeue(ws->st, job->id, ws->owner, 0);
		sleep(1);
		return;
	}
	snprintf(limit, sizeof limit, "%d", cfg->job_time_limit_s);
	char *argv[] = {"drilldyn", "--job-worker", ws->uploads_dir, limit, NULL};
	pthread_mutex_lock(&ws->lock);
	pid_t parent = getpid();
	pid_t pid = fork();
	if (pid == 0)
		child_exec(cfg, ifd[0], pfd[1], parent, argv, ws->envp);
	close(ifd[0]);
	if (pid > 0) {
		w->pid = pid;
		w->cancel = 0;
		snprintf(w->job_id, sizeof w->job_id, "%s", job->id);
		ws->running++;
	}
	pthread_mutex_unlock(&ws->lock);
	close(pfd[1]);
	if (pid > 0) {
		/* the request on the child's stdin; a child that died early gives EPIPE (SIGPIPE
		 * is ignored by the server), and its exit is handled below like any other */
		const char *q = job->canonical;
		size_t left = strlen(q);
		while (left > 0) {
			ssize_t n = write(ifd[1], q, left);
			if (n < 0 && errno == EINTR)
				continue;
			if (n <= 0)
				break;
			q += n;
			left -= (size_t)n;
		}
	}
	close(ifd[1]);
	if (pid < 0) {
		srv_log("job", "id=%s fork_failed=\"%s\"", job->id, strerror(errno));
		close(pfd[0]);
		store_job_requeue(ws->st, job->id, ws->owner, 0);
		sleep(1);
		return;
	}
	srv_log("job", "id=%s kind=%s status=running attempt=%d pid=%d", job->id, job->kind,
		job->attempts, (int)pid);

	for (;;) {
		struct pollfd p = {pfd[0], POLLIN, 0};
		int pr = poll(&p, 1, WORKER_POLL_MS);
		if (pr > 0) {
			int rr = reply_read(pfd[0], &r);
			if (rr <= 0 && !r.too_large)
				break; /* EOF: the child exited or died */
			reply_parse(w, job, &r);
			if (r.too_large) {
				kill(pid, SIGKILL);
				break;
			}
		} else if (pr < 0 && errno != EINTR) {
			kill(pid, SIGKILL);
			break;
		}
		double now = srv_mono();
		if (now - last_renew >= SRV_LEASE_S / 3.0) {
			last_renew = now;
			if (store_job_renew(ws->st, job->id, ws->owner, SRV_LEASE_S) == STORE_ECONFLICT &&
			    !lost) {
				lost = 1; /* cancelled, or re-queued by a sweep: the result is not ours */
				kill(pid, SIGKILL);
			}
		}
		if (!timed_out && now > t0 + cfg->job_time_limit_s + SRV_JOB_KILL_GRACE_S) {
			timed_out = 1;
			kill(pid, SIGKILL);
		}
		pthread_mutex_lock(&ws->lock);
		if (ws->stopping && ws->drain_deadline > 0 && now > ws->drain_deadline) {
			released = 1;
			if (!usr1_sent) {
				usr1_sent = 1;
				kill(pid, SIGUSR1); /* the child's cancel flag: stop cleanly */
			} else if (now > ws->drain_deadline + 1.0) {
				kill(pid, SIGKILL);
			}
		}
		pthread_mutex_unlock(&ws->lock);
	}
	close(pfd[0]);
	pthread_mutex_lock(&ws->lock);
	cancelled = w->cancel;
	w->pid = 0; /* from here the pid may be reaped: never signal it again */
	w->cancel = 0;
	w->job_id[0] = '\0';
	ws->running--;
	pthread_mutex_unlock(&ws->lock);
	while (waitpid(pid, &wst, 0) < 0 && errno == EINTR)
		;
	double secs = srv_mono() - t0;

	if (cancelled || lost) {
		srv_log("job", "id=%s kind=%s status=%s secs=%.3f", job->id, job->kind,
			cancelled ? "cancelled" : "lease_lost", secs);
		srv_waiters_notify(ws->waiters, job->id);
		goto out;
	}
	if (released && !r.result) {
		/* shutdown: not the job's fault, so the attempt does not count */
		if (store_job_requeue(ws->st, job->id, ws->owner, 0) == STORE_OK)
			srv_log("job", "id=%s kind=%s status=queued reason=\"server stopping\"",
				job->id, job->kind);
		goto out;
	}
	if (r.too_large) {
		snprintf(reason, sizeof reason, "the result is larger than %u MiB",
			 SRV_MAX_RESULT >> 20);
		worker_finish(w, job, JOB_FAILED, NULL, "limit_exceeded", reason, secs);
		goto out;
	}
	if (r.result && WIFEXITED(wst) && WEXITSTATUS(wst) == 0) {
		worker_finish(w, job, JOB_SUCCEEDED, r.result, NULL, NULL, secs);
		goto out;
	}
	if (r.got_error && strcmp(r.err_code, "timeout") != 0 && WIFEXITED(wst)) {
		if (r.err_path[0])
			store_job_set_error_path(w->ws->st, job->id, r.err_path);
		worker_finish(w, job, JOB_FAILED, NULL, r.err_code, r.err_message, secs);
		goto out;
	}
	if (timed_out || (r.got_error && strcmp(r.err_code, "timeout") == 0) ||
	    (WIFSIGNALED(wst) && WTERMSIG(wst) == SIGXCPU)) {
		snprintf(reason, sizeof reason, "job exceeded its time limit of %d s",
			 cfg->job_time_limit_s);
		worker_retry_or_fail(w, job, "timeout", reason, secs);
	} else if (WIFSIGNALED(wst)) {
		snprintf(reason, sizeof reason, "worker crashed (signal %d)", WTERMSIG(wst));
		worker_retry_or_fail(w, job, "worker_crashed", reason, secs);
	} else {
		snprintf(reason, sizeof reason, "worker exited with status %d without a result",
			 WIFEXITED(wst) ? WEXITSTATUS(wst) : -1);
		worker_retry_or_fail(w, job, "worker_crashed", reason, secs);
	}
out:
	free(r.buf);
	free(r.result);
}

static void *worker_thread(void *arg)
{
	worker_slot *w = arg;
	srv_workers *ws = w->ws;
	for (;;) {
		pthread_mutex_lock(&ws->lock);
		int stop = ws->stopping;
		unsigned long seq = ws->wake_seq;
		pthread_mutex_unlock(&ws->lock);
		if (stop)
			break;
		store_job job;
		int rc = store_job_claim(ws->st, ws->owner, SRV_LEASE_S, &job);
		if (rc == STORE_OK) {
			worker_run(w, &job);
			store_job_clear(&job);
			continue;
		}
		if (rc != STORE_ENOTFOUND)
			srv_log("server", "claim_failed=\"%s\"", store_strerror(rc));
		pthread_mutex_lock(&ws->lock);
		if (!ws->stopping && ws->wake_seq == seq) {
			struct timespec ts;
			clock_gettime(CLOCK_REALTIME, &ts);
			ts.tv_sec += (time_t)WORKER_IDLE_S;
			pthread_cond_timedwait(&ws->cond, &ws->lock, &ts);
		}
		pthread_mutex_unlock(&ws->lock);
	}
	return NULL;
}

/* Re-queues jobs whose lease expired (a worker that vanished, on this node or another). */
static void *worker_sweeper(void *arg)
{
	srv_workers *ws = arg;
	pthread_mutex_lock(&ws->lock);
	while (!ws->stopping) {
		struct timespec ts;
		clock_gettime(CLOCK_REALTIME, &ts);
		ts.tv_sec += SRV_SWEEP_S;
		pthread_cond_timedwait(&ws->cond, &ws->lock, &ts);
		if (ws->stopping)
			break;
		pthread_mutex_unlock(&ws->lock);
		int requeued = 0, failed = 0;
		if (store_requeue_expired(ws->st, SRV_MAX_ATTEMPTS, &requeued, &failed) == STORE_OK &&
		    (requeued || failed))
			srv_log("job", "expired_leases requeued=%d failed=%d", requeued, failed);
		pthread_mutex_lock(&ws->lock);
		if (requeued) {
			ws->wake_seq++;
			pthread_cond_broadcast(&ws->cond);
		}
	}
	pthread_mutex_unlock(&ws->lock);
	return NULL;
}

/* A worker forks while other threads may be logging: hold stderr's stdio lock across the
 * fork so that the child never inherits it locked by a thread it does not have. */
static void fork_prepare(void)
{
	flockfile(stderr);
}

static void fork_release(void)
{
	funlockfile(stderr);
}

static pthread_once_t fork_once = PTHREAD_ONCE_INIT;

static void fork_handlers(void)
{
	pthread_atfork(fork_prepare, fork_release, fork_release);
}

int srv_workers_start(srv_workers **out, store *st, const srv_config *cfg, const char *owner,
		      srv_waiters *waiters)
{
	srv_workers *ws = calloc(1, sizeof *ws);
	*out = NULL;
	if (!ws)
		return -1;
	pthread_once(&fork_once, fork_handlers);
	ws->st = st;
	ws->cfg = cfg;
	ws->waiters = waiters;
	snprintf(ws->owner, sizeof ws->owner, "%s", owner);
	snprintf(ws->uploads_dir, sizeof ws->uploads_dir, "%s/uploads", cfg->data_dir);
	/* job processes: one BLAS thread each (parallelism is across jobs), built before any
	 * fork since the child may not allocate */
	extern char **environ;
	size_t ne = 0;
	while (environ && environ[ne])
		ne++;
	ws->envp = calloc(ne + 2, sizeof *ws->envp);
	if (!ws->envp) {
		free(ws);
		return -1;
	}
	size_t k = 0;
	for (size_t i = 0; i < ne; i++)
		if (strncmp(environ[i], "OPENBLAS_NUM_THREADS=", 21) != 0)
			ws->envp[k++] = environ[i];
	ws->envp[k++] = "OPENBLAS_NUM_THREADS=1";
	ws->envp[k] = NULL;
	pthread_mutex_init(&ws->lock, NULL);
	pthread_cond_init(&ws->cond, NULL);
	ws->slots = calloc((size_t)cfg->workers, sizeof *ws->slots);
	if (!ws->slots) {
		free(ws->envp);
		free(ws);
		return -1;
	}
	for (int i = 0; i < cfg->workers; i++) {
		ws->slots[i].ws = ws;
		ws->slots[i].index = i;
		if (pthread_create(&ws->slots[i].thread, NULL, worker_thread, &ws->slots[i]) != 0)
			break;
		ws->nslots++;
	}
	if (pthread_create(&ws->sweeper, NULL, worker_sweeper, ws) == 0)
		ws->sweeper_started = 1;
	if (ws->nslots == 0) {
		srv_workers_stop(ws, 0);
		return -1;
	}
	*out = ws;
	return 0;
}

void srv_workers_wake(srv_workers *ws)
{
	pthread_mutex_lock(&ws->lock);
	ws->wake_seq++;
	/* broadcast: the sweeper waits on the same condition and must not eat the wake */
	pthread_cond_broadcast(&ws->cond);
	pthread_mutex_unlock(&ws->lock);
}

void srv_workers_cancel(srv_workers *ws, const char *job_id)
{
	pthread_mutex_lock(&ws->lock);
	for (int i = 0; i < ws->nslots; i++) {
		worker_slot *w = &ws->slots[i];
		if (w->pid > 0 && strcmp(w->job_id, job_id) == 0) {
			w->cancel = 1;
			kill(w->pid, SIGKILL); /* not yet reaped: w->pid is still our child */
		}
	}
	pthread_mutex_unlock(&ws->lock);
}

int srv_workers_running(const srv_workers *ws)
{
	srv_workers *m = (srv_workers *)ws;
	pthread_mutex_lock(&m->lock);
	int n = m->running;
	pthread_mutex_unlock(&m->lock);
	return n;
}

void srv_workers_stop(srv_workers *ws, int drain_s)
{
	if (!ws)
		return;
	pthread_mutex_lock(&ws->lock);
	ws->stopping = 1;
	ws->drain_deadline = srv_mono() + drain_s;
	pthread_cond_broadcast(&ws->cond);
	pthread_mutex_unlock(&ws->lock);
	for (int i = 0; i < ws->nslots; i++)
		pthread_join(ws->slots[i].thread, NULL);
	if (ws->sweeper_started)
		pthread_join(ws->sweeper, NULL);
	pthread_mutex_destroy(&ws->lock);
	pthread_cond_destroy(&ws->cond);
	free(ws->slots);
	free(ws->envp);
	free(ws);
}
