/* server/worker.c: the worker pool (DESIGN 4, issue 12). One thread per worker slot owns a
 * persistent job process (drilldyn --job-worker, started once, replaced when it dies or is
 * recycled) that runs the slot's jobs one after another; a committer thread stores finished
 * jobs in groups (one durable transaction for all results that arrived together) and only
 * then wakes their ?wait requests. A crash, a runaway allocation or a job past its time
 * limit kills only its worker process; the slot thread holds the job's lease, gives the
 * outcome to the committer and retries a crashed job once.
 *
 * Protocol over the worker's pipes, each message one type byte, a uint32 length (host
 * order: same machine) and the payload. To the worker (its stdin): 'J' the job's kind, NUL,
 * its canonical request; EOF asks it to exit. From the worker (its fd 3): 'P' progress (a
 * double), 'T' the seconds api_job_run took (a double), 'H' the batch headline of a result
 * (srv_headline: parsing the result is the job process's work, not the server's), then
 * exactly one of 'R' result JSON or 'E' an error (code, NUL, message) ends the job. The
 * worker never touches the store. */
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
#include <sys/uio.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

/* poll period of a slot thread while its job runs (ms): the latency of a cancel that
 * arrives by lease loss and of drain deadlines (results wake it at once). */
#define WORKER_POLL_MS 200
/* How long an idle slot sleeps when nothing wakes it (s): bounds the latency of jobs
 * re-queued by another node's sweep (ours wakes the slots). */
#define WORKER_IDLE_S 1.0
/* Seconds a recycled worker gets to exit on EOF before it is killed. */
#define WORKER_RETIRE_S 2

/* A finished job on its way to the store (committer queue); owns its strings. */
typedef struct commit_item {
	struct commit_item *next;
	char id[40], kind[48];
	int state, attempts;
	char *result, *headline, *code, *message;
	double secs, run_secs;
} commit_item;

/* A persistent job process; only its slot thread touches it. */
typedef struct {
	pid_t pid;  /* 0: none (started when a job needs one) */
	int in_fd;  /* its stdin: requests */
	int out_fd; /* its fd 3: replies */
	int jobs;   /* jobs it has run */
} worker_proc;

typedef struct {
	char *buf;
	size_t len, cap;
	double progress;
	double last_progress_t;
	double run_secs; /* 'T' payload */
	char *headline;  /* 'H' payload, NULL when none */
	char *result;    /* 'R' payload, NUL-terminated */
	char err_code[48];
	char err_message[512];
	char err_path[256]; /* the request field the error names, "" when none */
	int got_error;
	int too_large;
} child_reply;

typedef struct {
	struct srv_workers *ws;
	int index;
	pthread_t thread;
	char job_id[40];
	pid_t pid;  /* the process running job_id, 0 when none; changed under ws->lock */
	int cancel; /* set by srv_workers_cancel */
	worker_proc proc;
	child_reply r; /* reused across jobs */
	store_job held[SRV_MAX_CLAIM_GROUP]; /* claimed, not yet run: held[next..nheld) */
	int held_cancel[SRV_MAX_CLAIM_GROUP]; /* set by srv_workers_cancel (under ws->lock) */
	int nheld, next;                       /* changed under ws->lock */
	double avg_s; /* moving average of this slot's job durations (claim group size) */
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
	/* the committer: its own lock so that a commit never blocks claims or cancels */
	pthread_mutex_t cq_lock;
	pthread_cond_t cq_cond;
	commit_item *cq_head, *cq_tail;
	int cq_stop;
	pthread_t committer;
	int committer_started;
};

/* ---- Pipes ------------------------------------------------------------------------------ */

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

/* Reads exactly len bytes: 1, 0 on EOF before the first byte, -1 on error or a short read. */
static int read_all(int fd, void *buf, size_t len)
{
	char *p = buf;
	size_t got = 0;
	while (got < len) {
		ssize_t n = read(fd, p + got, len - got);
		if (n < 0 && errno == EINTR)
			continue;
		if (n <= 0)
			return n == 0 && got == 0 ? 0 : -1;
		got += (size_t)n;
	}
	return 1;
}

/* One message in one writev (header and both parts: one syscall, not three, per message);
 * a partial write is finished piecewise. */
static int msg_send(int fd, char type, const void *a, size_t alen, const void *b, size_t blen)
{
	unsigned char hdr[5];
	uint32_t len = (uint32_t)(alen + blen);
	hdr[0] = (unsigned char)type;
	memcpy(hdr + 1, &len, 4);
	struct iovec v[3] = {{hdr, sizeof hdr}, {(void *)a, alen}, {(void *)b, blen}};
	size_t total = sizeof hdr + alen + blen;
	ssize_t n;
	do
		n = writev(fd, v, 3);
	while (n < 0 && errno == EINTR);
	if (n < 0)
		return -1;
	/* what is left after a short write, part by part */
	size_t done = (size_t)n;
	for (int i = 0; i < 3 && done < total; i++) {
		if (done >= v[i].iov_len) {
			done -= v[i].iov_len;
			total -= v[i].iov_len;
			continue;
		}
		if (write_all(fd, (const char *)v[i].iov_base + done, v[i].iov_len - done) != 0)
			return -1;
		total -= v[i].iov_len;
		done = 0;
	}
	return 0;
}

/* ---- The job process ---------------------------------------------------------------------- */

static volatile int child_cancel; /* the job's cancel flag (SIGUSR1: drain) */

static void child_on_usr1(int sig)
{
	(void)sig;
	child_cancel = 1;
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
	msg_send(c->fd, 'P', &fraction, sizeof fraction, NULL, 0);
}

/* RLIMIT_CPU of a process that lives for many jobs: the soft limit is re-armed before each
 * job at the CPU time used so far plus this job's allowance, so CPU time never accumulates
 * across jobs into a false kill (SIGXCPU ends a job that spins past its allowance even if
 * the server's wall-clock deadline were not enforced). The hard limit is unlimited: the
 * wall deadline of the slot thread is the real bound. */
static void child_arm_cpu(int limit_s)
{
	struct rusage ru;
	if (getrusage(RUSAGE_SELF, &ru) != 0)
		return;
	rlim_t used = (rlim_t)(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec + 1);
	struct rlimit rc = {used + (rlim_t)limit_s + SRV_JOB_KILL_GRACE_S, RLIM_INFINITY};
	setrlimit(RLIMIT_CPU, &rc);
}

/* Reads the next 'J' request into *buf (grown up to SRV_MAX_WORKER_INPUT), *canonical
 * pointing into it after the kind: 1, 0 on EOF (the server asks us to exit), -1 on a broken
 * message. */
static int child_read_job(char **buf, size_t *cap, const char **canonical)
{
	unsigned char hdr[5];
	uint32_t n;
	int rc = read_all(STDIN_FILENO, hdr, sizeof hdr);
	if (rc <= 0)
		return rc;
	memcpy(&n, hdr + 1, 4);
	if (hdr[0] != 'J' || n >= SRV_MAX_WORKER_INPUT)
		return -1;
	if ((size_t)n + 1 > *cap) {
		char *p = realloc(*buf, (size_t)n + 1);
		if (!p)
			return -1;
		*buf = p;
		*cap = (size_t)n + 1;
	}
	if (n > 0 && read_all(STDIN_FILENO, *buf, n) != 1)
		return -1;
	(*buf)[n] = '\0';
	size_t kl = strnlen(*buf, n);
	if (kl == n)
		return -1;
	*canonical = *buf + kl + 1;
	return 1;
}

/* One job: runs the canonical request and sends 'T' then 'R' or 'E'. 0, or -1 when the
 * reply could not be written (the server is gone). */
static int child_run_job(const char *kind, const char *canonical, const char *uploads_dir,
			 int limit_s, int wfd)
{
	api_error err;
	char *result = NULL, *headline = NULL;
	int rc = 0;
	child_cancel = 0;
	child_arm_cpu(limit_s);
	child_progress_ctx pc = {wfd, 0, 0};
	double t0 = srv_mono();
	eng_control ctl = {
	    .cancel = &child_cancel,
	    .deadline = t0 + limit_s,
	    .progress = child_progress,
	    .progress_ctx = &pc,
	};
	memset(&err, 0, sizeof err);
	int ok = api_job_run(canonical, uploads_dir, &ctl, &result, &err) == 0 && result;
	double secs = srv_mono() - t0;
	if (msg_send(wfd, 'T', &secs, sizeof secs, NULL, 0) != 0)
		rc = -1;
	else if (ok) {
		headline = srv_headline(kind, result);
		if (headline && msg_send(wfd, 'H', headline, strlen(headline), NULL, 0) != 0)
			rc = -1;
		else
			rc = msg_send(wfd, 'R', result, strlen(result), NULL, 0);
	} else {
		if (!err.code[0])
			snprintf(err.code, sizeof err.code, "%s", "engine_error");
		/* code NUL message NUL path: the parent's message read stops at the NUL */
		char mp[sizeof err.message + sizeof err.path + 1];
		size_t ml = strlen(err.message), pl = strlen(err.path);
		memcpy(mp, err.message, ml + 1);
		memcpy(mp + ml + 1, err.path, pl);
		rc = msg_send(wfd, 'E', err.code, strlen(err.code) + 1, mp, ml + 1 + pl);
	}
	free(result);
	free(headline);
	return rc;
}

/* The job process (build/drilldyn --job-worker UPLOADS LIMIT), a fresh process image
 * (execve of this binary): nothing of the server's threads, locks or allocator state
 * crosses into it. Runs requests from stdin one after another until EOF, replying on fd 3;
 * its per-process set-up (libraries, OpenBLAS, FFTW plans) is made once and reused.
 * Returns the process exit status. */
int srv_worker_exec_main(int argc, char **argv)
{
	struct sigaction sa;
	char *buf = NULL;
	const char *canonical = NULL;
	size_t cap = 0;
	int status = 0;
	const int wfd = 3;

	if (argc < 4)
		return 2;
	memset(&sa, 0, sizeof sa);
	sa.sa_handler = child_on_usr1;
	sigaction(SIGUSR1, &sa, NULL);
	const char *uploads_dir = argv[2];
	long limit = strtol(argv[3], NULL, 10);
	if (limit < 1)
		limit = 1;
	for (;;) {
		int rc = child_read_job(&buf, &cap, &canonical);
		if (rc <= 0) {
			status = rc == 0 ? 0 : 116;
			break;
		}
		if (child_run_job(buf, canonical, uploads_dir, (int)limit, wfd) != 0) {
			status = 112;
			break;
		}
	}
	free(buf);
	/* as a job process always has: no atexit handlers of the libraries (OpenBLAS' thread
	 * pool teardown) between the last reply and the exit the slot waits for */
	_exit(status);
}

/* In the forked child, before execve: only async-signal-safe calls from here on (the
 * server is multi-threaded). argv and envp were built by the parent before fork. */
static void child_exec(const srv_config *cfg, int rfd, int wfd, pid_t parent, char *const *argv,
		       char *const *envp)
{
	struct sigaction sa;
	sigset_t none;

	/* die with the server: a worker never outlives the parent that holds its leases (the
	 * slot thread that forks lives as long as the server) */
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
	/* stdin: requests; fd 3: replies; nothing else of the server (listening socket,
	 * database, lock file, a sibling's pipe whose write end would hide that sibling's
	 * exit from its slot thread) */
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
	/* the first job's allowance; the worker re-arms it before every job (child_arm_cpu) */
	rlim_t cpu = (rlim_t)cfg->job_time_limit_s + SRV_JOB_KILL_GRACE_S;
	struct rlimit rc = {cpu, RLIM_INFINITY};
	setrlimit(RLIMIT_CPU, &rc);
	execve("/proc/self/exe", argv, envp);
	_exit(113);
}

/* ---- A slot's worker process ------------------------------------------------------------ */

/* Starts the slot's job process. 0, or -1 (logged) when pipes or fork failed. */
static int proc_spawn(worker_slot *w)
{
	srv_workers *ws = w->ws;
	const srv_config *cfg = ws->cfg;
	int req[2] = {-1, -1}, rep[2] = {-1, -1};
	char limit[32];
	int result = -1;

	if (pipe2(req, O_CLOEXEC) != 0 || pipe2(rep, O_CLOEXEC) != 0) {
		srv_log("server", "worker=%d pipe_failed=\"%s\"", w->index, strerror(errno));
		goto out;
	}
	snprintf(limit, sizeof limit, "%d", cfg->job_time_limit_s);
	char *argv[] = {"drilldyn", "--job-worker", ws->uploads_dir, limit, NULL};
	pid_t parent = getpid();
	pid_t pid = fork();
	if (pid == 0)
		child_exec(cfg, req[0], rep[1], parent, argv, ws->envp);
	if (pid < 0) {
		srv_log("server", "worker=%d fork_failed=\"%s\"", w->index, strerror(errno));
		goto out;
	}
	w->proc.pid = pid;
	w->proc.in_fd = req[1];
	w->proc.out_fd = rep[0];
	w->proc.jobs = 0;
	req[1] = rep[0] = -1;
	srv_log("server", "worker=%d status=started pid=%d", w->index, (int)pid);
	result = 0;
out:
	for (int k = 0; k < 2; k++) {
		if (req[k] >= 0)
			close(req[k]);
		if (rep[k] >= 0)
			close(rep[k]);
	}
	return result;
}

/* Closes the pipes and reaps the process (killed first when kill_it, else given
 * WORKER_RETIRE_S to exit on EOF). Returns its wait status. */
static int proc_reap(worker_slot *w, int kill_it)
{
	int wst = 0;
	if (w->proc.pid <= 0)
		return 0;
	close(w->proc.in_fd); /* EOF: a healthy worker exits 0 */
	if (kill_it) {
		kill(w->proc.pid, SIGKILL);
	} else {
		/* it closes fd 3 when it exits: wait for that EOF, bounded */
		double end = srv_mono() + WORKER_RETIRE_S;
		char sink[256];
		for (;;) {
			struct pollfd p = {w->proc.out_fd, POLLIN, 0};
			int left = (int)((end - srv_mono()) * 1000);
			if (left <= 0 || poll(&p, 1, left) <= 0 || read(w->proc.out_fd, sink, sizeof sink) <= 0)
				break;
		}
		kill(w->proc.pid, SIGKILL); /* harmless when it has exited: not yet reaped */
	}
	close(w->proc.out_fd);
	while (waitpid(w->proc.pid, &wst, 0) < 0 && errno == EINTR)
		;
	memset(&w->proc, 0, sizeof w->proc);
	return wst;
}

/* Resident bytes of a process (/proc/PID/statm), 0 when unknown. */
static unsigned long long proc_rss(pid_t pid)
{
	char path[64], buf[128];
	unsigned long long rss = 0;
	snprintf(path, sizeof path, "/proc/%d/statm", (int)pid);
	int fd = open(path, O_RDONLY | O_CLOEXEC);
	if (fd < 0)
		return 0;
	ssize_t n = read(fd, buf, sizeof buf - 1);
	close(fd);
	if (n > 0) {
		buf[n] = '\0';
		char *p = strchr(buf, ' ');
		if (p)
			rss = strtoull(p + 1, NULL, 10) * (unsigned long long)sysconf(_SC_PAGESIZE);
	}
	return rss;
}

/* After a job the worker survived: replaced when it has run worker_max_jobs, holds more
 * than worker_max_rss, or the job failed (whatever state a failed job left behind, the
 * next job does not inherit it). */
static void proc_maybe_recycle(worker_slot *w, int job_failed)
{
	const srv_config *cfg = w->ws->cfg;
	unsigned long long rss = proc_rss(w->proc.pid);
	const char *why = job_failed ? "job_failed"
			  : w->proc.jobs >= cfg->worker_max_jobs ? "max_jobs"
			  : rss > cfg->worker_max_rss ? "max_rss" : NULL;
	if (!why)
		return;
	int jobs = w->proc.jobs;
	pid_t pid = w->proc.pid;
	proc_reap(w, 0);
	srv_log("server", "worker=%d status=recycled pid=%d jobs=%d rss_kb=%llu reason=%s",
		w->index, (int)pid, jobs, rss >> 10, why);
}

/* ---- Replies ------------------------------------------------------------------------------ */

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
		} else if (type == 'T' && n == sizeof(double)) {
			memcpy(&r->run_secs, p, sizeof(double));
		} else if (type == 'H' && !r->headline) {
			r->headline = strndup(p, n); /* NULL when out of memory: no headline */
		} else if (type == 'R' && !r->result) {
			r->result = malloc((size_t)n + 1);
			if (r->result) {
				memcpy(r->result, p, n);
				r->result[n] = '\0';
			} else {
				r->too_large = 1;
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

/* Forgets the last job's reply; the buffer is kept (shrunk back after a large result). */
static void reply_reset(child_reply *r)
{
	free(r->result);
	free(r->headline);
	if (r->cap > (1u << 20)) {
		free(r->buf);
		r->buf = NULL;
		r->cap = 0;
	}
	char *buf = r->buf;
	size_t cap = r->cap;
	memset(r, 0, sizeof *r);
	r->buf = buf;
	r->cap = cap;
}

/* ---- The committer: group commit, then wake-ups ------------------------------------------ */

/* Queues a finished job for the committer. result and headline: stolen (may be NULL). */
static void commit_push(srv_workers *ws, const store_job *job, int state, char *result,
			char *headline, const char *code, const char *message, double secs,
			double run_secs)
{
	commit_item *c = calloc(1, sizeof *c);
	if (!c) {
		/* the lease expires and the sweep re-queues the job: nothing is lost */
		srv_log("job", "id=%s finish_failed=\"out of memory\"", job->id);
		free(result);
		free(headline);
		return;
	}
	snprintf(c->id, sizeof c->id, "%s", job->id);
	snprintf(c->kind, sizeof c->kind, "%s", job->kind);
	c->state = state;
	c->attempts = job->attempts;
	c->result = result;
	c->headline = headline;
	c->code = code ? strdup(code) : NULL;
	c->message = message ? strdup(message) : NULL;
	c->secs = secs;
	c->run_secs = run_secs;
	pthread_mutex_lock(&ws->cq_lock);
	if (ws->cq_tail)
		ws->cq_tail->next = c;
	else
		ws->cq_head = c;
	ws->cq_tail = c;
	pthread_cond_signal(&ws->cq_cond);
	pthread_mutex_unlock(&ws->cq_lock);
}

static void commit_free(commit_item *c)
{
	free(c->result);
	free(c->headline);
	free(c->code);
	free(c->message);
	free(c);
}

/* Stores a group of finished jobs in one transaction, logs them and wakes their waiters
 * (only after the commit: an answered ?wait is never lost). Frees the list. */
/* One store_job_finish_many of the list's n jobs into f: its status. */
static int commit_try(srv_workers *ws, commit_item *list, store_finish *f, int n)
{
	commit_item *c = list;
	for (int i = 0; i < n; i++, c = c->next)
		f[i] = (store_finish){c->id, c->state, c->result, c->headline, c->code, c->message, 0};
	return store_job_finish_many(ws->st, ws->owner, f, n);
}

/* The disk is full: a result that cannot be stored fails its job at once (issue 19), with
 * a row small enough to fit where the result did not, instead of leaving it running until
 * its lease expires and another worker computes it again for nothing. */
static void commit_fail_results(commit_item *list)
{
	for (commit_item *c = list; c; c = c->next) {
		if (c->state != JOB_SUCCEEDED)
			continue;
		char msg[160];
		snprintf(msg, sizeof msg,
			 "the result (%zu bytes) could not be stored: the server's disk is full",
			 c->result ? strlen(c->result) : 0);
		free(c->result);
		free(c->headline);
		free(c->code);
		free(c->message);
		c->result = c->headline = NULL;
		c->state = JOB_FAILED;
		c->code = strdup("insufficient_storage");
		c->message = strdup(msg);
	}
}

static void commit_group(srv_workers *ws, commit_item *list, int n)
{
	store_finish f[SRV_MAX_COMMIT_GROUP];
	commit_item *c;
	int rc = commit_try(ws, list, f, n);
	if (rc == STORE_ENOSPACE) {
		srv_log("server", "group_commit_failed=\"%s\" jobs=%d action=fail_results",
			store_strerror(rc), n);
		commit_fail_results(list);
		rc = commit_try(ws, list, f, n);
	}
	if (rc != STORE_OK)
		srv_log("server", "group_commit_failed=\"%s\" jobs=%d", store_strerror(rc), n);
	c = list;
	for (int i = 0; i < n; i++) {
		commit_item *next = c->next;
		if (f[i].status == STORE_OK)
			srv_log("job", "id=%s kind=%s status=%s attempt=%d secs=%.6f run_secs=%.6f "
				"group=%d%s%s%s%s%s", c->id, c->kind, store_state_name(c->state),
				c->attempts, c->secs, c->run_secs, n, c->code ? " code=" : "",
				c->code ? c->code : "", c->message ? " reason=\"" : "",
				c->message ? c->message : "", c->message ? "\"" : "");
		else
			srv_log("job", "id=%s finish_failed=\"%s\"", c->id, store_strerror(f[i].status));
		srv_waiters_notify(ws->waiters, c->id);
		commit_free(c);
		c = next;
	}
}

/* Takes whatever has arrived (up to SRV_MAX_COMMIT_GROUP) while the previous commit was
 * waiting for the disk: the group grows with the load, one fsync per group. */
static void *worker_committer(void *arg)
{
	srv_workers *ws = arg;
	pthread_mutex_lock(&ws->cq_lock);
	for (;;) {
		while (!ws->cq_head && !ws->cq_stop)
			pthread_cond_wait(&ws->cq_cond, &ws->cq_lock);
		if (!ws->cq_head)
			break; /* stopping, and everything is committed */
		commit_item *list = ws->cq_head, *last = list;
		int n = 1;
		while (last->next && n < SRV_MAX_COMMIT_GROUP) {
			last = last->next;
			n++;
		}
		ws->cq_head = last->next;
		if (!ws->cq_head)
			ws->cq_tail = NULL;
		last->next = NULL;
		pthread_mutex_unlock(&ws->cq_lock);
		commit_group(ws, list, n);
		pthread_mutex_lock(&ws->cq_lock);
	}
	pthread_mutex_unlock(&ws->cq_lock);
	return NULL;
}

/* ---- One job on the slot's worker --------------------------------------------------------- */

typedef struct {
	double t0, last_renew;
	int timed_out, lost, released, usr1_sent, dead, cancelled;
	int wst;
} job_run;

/* A crash: retry once, then fail with the reason. */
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
	commit_push(ws, job, JOB_FAILED, NULL, NULL, code, reason, secs, 0);
}

/* Renews the lease of the running job and of the jobs held for later. */
static void worker_renew(worker_slot *w, const store_job *job, job_run *jr)
{
	srv_workers *ws = w->ws;
	if (store_job_renew(ws->st, job->id, ws->owner, SRV_LEASE_S) == STORE_ECONFLICT &&
	    !jr->lost) {
		jr->lost = 1; /* cancelled, or re-queued by a sweep: the result is not ours */
		kill(w->proc.pid, SIGKILL);
	}
	for (int i = w->next; i < w->nheld; i++)
		store_job_renew(ws->st, w->held[i].id, ws->owner, SRV_LEASE_S);
}

/* The checks of a running job between replies: lease, wall deadline, drain. */
static void worker_check(worker_slot *w, const store_job *job, job_run *jr)
{
	srv_workers *ws = w->ws;
	double now = srv_mono();
	pid_t pid = w->proc.pid;
	if (now - jr->last_renew >= SRV_LEASE_S / 3.0) {
		jr->last_renew = now;
		worker_renew(w, job, jr);
	}
	/* the wall deadline: the job process is past its own (it checks ctl.deadline) plus a
	 * grace, so it is stuck; killing it is the only way to get the core back */
	if (!jr->timed_out && now > jr->t0 + ws->cfg->job_time_limit_s + SRV_JOB_KILL_GRACE_S) {
		jr->timed_out = 1;
		kill(pid, SIGKILL);
	}
	pthread_mutex_lock(&ws->lock);
	if (ws->stopping && ws->drain_deadline > 0 && now > ws->drain_deadline) {
		jr->released = 1;
		if (!jr->usr1_sent) {
			jr->usr1_sent = 1;
			kill(pid, SIGUSR1); /* the job's cancel flag: stop cleanly */
		} else if (now > ws->drain_deadline + 1.0) {
			kill(pid, SIGKILL);
		}
	}
	pthread_mutex_unlock(&ws->lock);
}

/* Sends the job to the slot's worker (started first when there is none). 0, or -1 when no
 * worker could be started. */
static int worker_send(worker_slot *w, const store_job *job)
{
	srv_workers *ws = w->ws;
	if (w->proc.pid <= 0 && proc_spawn(w) != 0)
		return -1;
	pthread_mutex_lock(&ws->lock);
	w->pid = w->proc.pid;
	w->cancel = 0;
	snprintf(w->job_id, sizeof w->job_id, "%s", job->id);
	ws->running++;
	pthread_mutex_unlock(&ws->lock);
	w->proc.jobs++;
	srv_log("job", "id=%s kind=%s status=running attempt=%d pid=%d", job->id, job->kind,
		job->attempts, (int)w->proc.pid);
	/* a worker that died meanwhile gives EPIPE (SIGPIPE is ignored by the server); its
	 * exit is then seen as EOF on its replies like any other death */
	msg_send(w->proc.in_fd, 'J', job->kind, strlen(job->kind) + 1, job->canonical,
		 strlen(job->canonical));
	return 0;
}

/* Reads the worker's replies until the job's 'R' or 'E', its death or its kill. */
static void worker_wait(worker_slot *w, const store_job *job, job_run *jr)
{
	child_reply *r = &w->r;
	for (;;) {
		struct pollfd p = {w->proc.out_fd, POLLIN, 0};
		int pr = poll(&p, 1, WORKER_POLL_MS);
		if (pr > 0) {
			int rr = reply_read(w->proc.out_fd, r);
			if (rr <= 0 && !r->too_large) {
				jr->dead = 1; /* EOF: the worker exited or died */
				break;
			}
			reply_parse(w, job, r);
			if (r->too_large) {
				kill(w->proc.pid, SIGKILL);
				jr->dead = 1;
				break;
			}
			if (r->result || r->got_error)
				break;
		} else if (pr < 0 && errno != EINTR) {
			kill(w->proc.pid, SIGKILL);
			jr->dead = 1;
			break;
		}
		worker_check(w, job, jr);
	}
}

/* Why a job ended without a result, from its reply and its worker's wait status. */
static void worker_judge_failure(worker_slot *w, const store_job *job, const job_run *jr,
				 double secs)
{
	const child_reply *r = &w->r;
	const int wst = jr->wst;
	char reason[256];
	int timeout_e = r->got_error && strcmp(r->err_code, "timeout") == 0;
	if (r->too_large) {
		snprintf(reason, sizeof reason, "the result is larger than %u MiB",
			 SRV_MAX_RESULT >> 20);
		commit_push(w->ws, job, JOB_FAILED, NULL, NULL, "limit_exceeded", reason, secs, r->run_secs);
	} else if (r->got_error && !timeout_e && (!jr->dead || WIFEXITED(wst))) {
		if (r->err_path[0])
			store_job_set_error_path(w->ws->st, job->id, r->err_path);
		commit_push(w->ws, job, JOB_FAILED, NULL, NULL, r->err_code, r->err_message, secs,
			    r->run_secs);
	} else if (jr->timed_out || timeout_e ||
		   (jr->dead && WIFSIGNALED(wst) && WTERMSIG(wst) == SIGXCPU)) {
		/* not retried: the same request would use its whole time limit again (issue 19,
		 * cost control) */
		snprintf(reason, sizeof reason, "job exceeded its time limit of %d s",
			 w->ws->cfg->job_time_limit_s);
		commit_push(w->ws, job, JOB_FAILED, NULL, NULL, "timeout", reason, secs, r->run_secs);
	} else if (jr->dead && WIFSIGNALED(wst)) {
		snprintf(reason, sizeof reason, "worker crashed (signal %d)", WTERMSIG(wst));
		worker_retry_or_fail(w, job, "worker_crashed", reason, secs);
	} else {
		snprintf(reason, sizeof reason, "worker exited with status %d without a result",
			 WIFEXITED(wst) ? WEXITSTATUS(wst) : -1);
		worker_retry_or_fail(w, job, "worker_crashed", reason, secs);
	}
}

/* The job has ended on the worker (or the worker with it): store the outcome. */
static void worker_judge(worker_slot *w, const store_job *job, job_run *jr)
{
	srv_workers *ws = w->ws;
	child_reply *r = &w->r;
	double secs = srv_mono() - jr->t0;
	if (jr->cancelled || jr->lost) {
		srv_log("job", "id=%s kind=%s status=%s secs=%.3f", job->id, job->kind,
			jr->cancelled ? "cancelled" : "lease_lost", secs);
		srv_waiters_notify(ws->waiters, job->id);
	} else if (jr->released && !r->result) {
		/* shutdown: not the job's fault, so the attempt does not count */
		if (store_job_requeue(ws->st, job->id, ws->owner, 0) == STORE_OK)
			srv_log("job", "id=%s kind=%s status=queued reason=\"server stopping\"",
				job->id, job->kind);
	} else if (r->result && !r->too_large) {
		commit_push(ws, job, JOB_SUCCEEDED, r->result, r->headline, NULL, NULL, secs,
			    r->run_secs);
		r->result = r->headline = NULL; /* stolen */
	} else {
		worker_judge_failure(w, job, jr, secs);
	}
}

/* Runs one claimed job on the slot's worker process and hands its outcome on. */
static void worker_run(worker_slot *w, store_job *job)
{
	srv_workers *ws = w->ws;
	job_run jr;
	memset(&jr, 0, sizeof jr);
	jr.t0 = jr.last_renew = srv_mono();
	reply_reset(&w->r);
	/* a job shorter than one progress period never writes progress: the store is for the
	 * results (the committer), and a progress write would wait behind a group's fsync */
	w->r.last_progress_t = jr.t0;
	/* a shared store: the job's upload may have been made on another node */
	int up = srv_upload_ensure(ws->st, job->canonical, ws->uploads_dir);
	if (up != STORE_OK && up != STORE_ENOTFOUND) {
		srv_log("job", "id=%s upload_fetch_failed=\"%s\"", job->id, store_strerror(up));
		store_job_requeue(ws->st, job->id, ws->owner, 0);
		sleep(1);
		return;
	}
	if (worker_send(w, job) != 0) {
		store_job_requeue(ws->st, job->id, ws->owner, 0);
		sleep(1);
		return;
	}
	worker_wait(w, job, &jr);
	pthread_mutex_lock(&ws->lock);
	jr.cancelled = w->cancel;
	w->pid = 0; /* from here the pid may be reaped: never signal it again */
	w->cancel = 0;
	w->job_id[0] = '\0';
	ws->running--;
	pthread_mutex_unlock(&ws->lock);
	/* a cancel SIGKILLed it, possibly just after its reply: it is gone either way */
	if (jr.dead || jr.cancelled || jr.lost)
		jr.wst = proc_reap(w, 1);
	worker_judge(w, job, &jr);
	double secs = srv_mono() - jr.t0;
	w->avg_s = w->avg_s > 0 ? 0.7 * w->avg_s + 0.3 * secs : secs;
	if (w->proc.pid > 0)
		proc_maybe_recycle(w, w->r.got_error || w->r.too_large);
}

/* Jobs to claim at once: a group only while this slot's jobs are short, so a group holds
 * about SRV_CLAIM_GROUP_S of work and an interactive job queued behind it waits no longer. */
static int worker_group_size(const worker_slot *w)
{
	if (!(w->avg_s > 0))
		return 1;
	double k = SRV_CLAIM_GROUP_S / w->avg_s;
	return k >= SRV_MAX_CLAIM_GROUP ? SRV_MAX_CLAIM_GROUP : k < 1 ? 1 : (int)k;
}

/* Returns the jobs held but not run to the queue (stopping), attempts not counted. */
static void worker_release_held(worker_slot *w)
{
	for (int i = w->next; i < w->nheld; i++) {
		store_job_requeue(w->ws->st, w->held[i].id, w->ws->owner, 0);
		store_job_clear(&w->held[i]);
	}
	pthread_mutex_lock(&w->ws->lock);
	w->nheld = w->next = 0;
	pthread_mutex_unlock(&w->ws->lock);
}

/* Waits for a wake-up (a job queued, a sweep, stop) unless one came since seq. */
static void worker_idle(srv_workers *ws, unsigned long seq)
{
	pthread_mutex_lock(&ws->lock);
	if (!ws->stopping && ws->wake_seq == seq) {
		struct timespec ts;
		clock_gettime(CLOCK_REALTIME, &ts);
		ts.tv_sec += (time_t)WORKER_IDLE_S;
		pthread_cond_timedwait(&ws->cond, &ws->lock, &ts);
	}
	pthread_mutex_unlock(&ws->lock);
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
		if (w->next < w->nheld) {
			/* the next held job at once: no timer, no store round trip */
			pthread_mutex_lock(&ws->lock);
			int cancelled = w->held_cancel[w->next];
			pthread_mutex_unlock(&ws->lock);
			int i = w->next;
			if (cancelled)
				srv_log("job", "id=%s kind=%s status=cancelled secs=0", w->held[i].id,
					w->held[i].kind);
			else
				worker_run(w, &w->held[i]);
			pthread_mutex_lock(&ws->lock);
			w->next++; /* out of srv_workers_cancel's sight before it is cleared */
			pthread_mutex_unlock(&ws->lock);
			store_job_clear(&w->held[i]);
			continue;
		}
		int n = 0;
		int rc = store_job_claim_many(ws->st, ws->owner, SRV_LEASE_S, worker_group_size(w),
					      w->held, &n);
		pthread_mutex_lock(&ws->lock);
		memset(w->held_cancel, 0, sizeof w->held_cancel);
		w->next = 0;
		w->nheld = n;
		pthread_mutex_unlock(&ws->lock);
		if (rc == STORE_OK)
			continue;
		if (rc != STORE_ENOTFOUND)
			srv_log("server", "claim_failed=\"%s\"", store_strerror(rc));
		worker_idle(ws, seq);
	}
	worker_release_held(w);
	if (w->proc.pid > 0)
		proc_reap(w, 0);
	reply_reset(&w->r);
	free(w->r.buf);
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

/* A slot forks while other threads may be logging: hold stderr's stdio lock across the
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

/* The environment of job processes: ours with one BLAS thread each (parallelism is across
 * jobs), built before any fork since the child may not allocate. NULL when out of memory. */
static char **worker_envp(void)
{
	extern char **environ;
	size_t ne = 0, k = 0;
	while (environ && environ[ne])
		ne++;
	char **envp = calloc(ne + 2, sizeof *envp);
	if (!envp)
		return NULL;
	for (size_t i = 0; i < ne; i++)
		if (strncmp(environ[i], "OPENBLAS_NUM_THREADS=", 21) != 0)
			envp[k++] = environ[i];
	envp[k++] = "OPENBLAS_NUM_THREADS=1";
	envp[k] = NULL;
	return envp;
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
	pthread_mutex_init(&ws->lock, NULL);
	pthread_cond_init(&ws->cond, NULL);
	pthread_mutex_init(&ws->cq_lock, NULL);
	pthread_cond_init(&ws->cq_cond, NULL);
	ws->envp = worker_envp();
	ws->slots = calloc((size_t)cfg->workers, sizeof *ws->slots);
	if (!ws->envp || !ws->slots) {
		srv_workers_stop(ws, 0);
		return -1;
	}
	if (pthread_create(&ws->committer, NULL, worker_committer, ws) == 0)
		ws->committer_started = 1;
	for (int i = 0; ws->committer_started && i < cfg->workers; i++) {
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
		/* claimed in a group but not started: skipped when its turn comes */
		for (int k = w->next; k < w->nheld; k++)
			if (strcmp(w->held[k].id, job_id) == 0)
				w->held_cancel[k] = 1;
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
	/* the slots are done: commit what they finished, then the committer ends */
	pthread_mutex_lock(&ws->cq_lock);
	ws->cq_stop = 1;
	pthread_cond_signal(&ws->cq_cond);
	pthread_mutex_unlock(&ws->cq_lock);
	if (ws->committer_started)
		pthread_join(ws->committer, NULL);
	pthread_mutex_destroy(&ws->lock);
	pthread_cond_destroy(&ws->cond);
	pthread_mutex_destroy(&ws->cq_lock);
	pthread_cond_destroy(&ws->cq_cond);
	free(ws->slots);
	free(ws->envp);
	free(ws);
}
