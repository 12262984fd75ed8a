/* server/main.c: build/drilldyn: parses the command line (DESIGN 4.1), locks the data
 * directory, opens the store, starts workers and HTTP, and stops cleanly on SIGTERM/SIGINT. */
#include "srv.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <libgen.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

static int main_mkdir(const char *path)
{
	if (mkdir(path, 0750) == 0 || errno == EEXIST)
		return 0;
	return -1;
}

/* Partial uploads of a server that was killed mid-request. */
static void main_clean_uploads(const char *dir)
{
	DIR *d = opendir(dir);
	struct dirent *e;
	char path[SRV_MAX_FSPATH + 300];
	if (!d)
		return;
	while ((e = readdir(d)) != NULL) {
		size_t n = strlen(e->d_name);
		if (strncmp(e->d_name, "tmp-", 4) == 0 && n > 5 &&
		    strcmp(e->d_name + n - 5, ".part") == 0) {
			if (snprintf(path, sizeof path, "%s/%s", dir, e->d_name) < (int)sizeof path)
				unlink(path);
		}
	}
	closedir(d);
}

static int main_file_exists(const char *dir, const char *name)
{
	char path[SRV_MAX_FSPATH + 64];
	struct stat sb;
	snprintf(path, sizeof path, "%s/%s", dir, name);
	return stat(path, &sb) == 0;
}

/* The dashboard: the config's static, else ./static, else <binary>/../share/drilldyn/static
 * (make install's layout), else <binary>/../static. */
static void main_static_dir(srv_config *cfg)
{
	char exe[SRV_MAX_FSPATH], share[SRV_MAX_FSPATH + 32];
	if (cfg->static_dir[0])
		return;
	if (main_file_exists("static", "index.html")) {
		snprintf(cfg->static_dir, sizeof cfg->static_dir, "%s", "static");
		return;
	}
	ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
	if (n > 0) {
		exe[n] = '\0';
		char *bindir = dirname(exe);
		snprintf(share, sizeof share, "%s/../share/drilldyn/static", bindir);
		if (!main_file_exists(share, "index.html"))
			snprintf(share, sizeof share, "%s/../static", bindir);
		size_t len = strlen(share);
		if (len >= sizeof cfg->static_dir)
			len = 0; /* too long a path: no dashboard rather than a truncated one */
		memcpy(cfg->static_dir, share, len);
		cfg->static_dir[len] = '\0';
	} else {
		snprintf(cfg->static_dir, sizeof cfg->static_dir, "%s", "static");
	}
}

/* What a shared store's listener wakes: waiters of a job another node ended, idle workers
 * when another node queued work. A job that ended elsewhere while this node runs it (a
 * cancel sent to another node, a lease another node's sweep failed) is stopped here at
 * once: its result could not be stored anyway (the finish checks the lease), and without
 * this the worker would run on until its next lease renewal found the job gone. This
 * node's own ended jobs are no longer in a slot when their notification comes back. */
typedef struct {
	srv_waiters *waiters;
	srv_workers *ws;
} main_events;

static void main_on_event(void *ctx, int event, const char *job_id)
{
	main_events *ev = ctx;
	if (event == STORE_EVENT_ENDED && job_id[0]) {
		srv_workers_cancel(ev->ws, job_id);
		srv_waiters_notify(ev->waiters, job_id);
	}
	else if (event == STORE_EVENT_QUEUED)
		srv_workers_wake(ev->ws);
}

/* Creates the data directory and its uploads folder, takes the directory's lock (one
 * server per data directory: held as long as this process lives) and clears unfinished
 * uploads. Returns the lock's descriptor, or -1 after saying why on stderr. */
static int main_data_dir(const srv_config *cfg)
{
	char path[SRV_MAX_FSPATH + 64];
	int fd = -1;
	snprintf(path, sizeof path, "%s/uploads", cfg->data_dir);
	if (main_mkdir(cfg->data_dir) != 0 || main_mkdir(path) != 0) {
		fprintf(stderr, "drilldyn: cannot create %s: %s\n", path, strerror(errno));
		goto out;
	}
	snprintf(path, sizeof path, "%s/lock", cfg->data_dir);
	fd = open(path, O_RDWR | O_CREAT | O_CLOEXEC, 0600);
	if (fd < 0 || flock(fd, LOCK_EX | LOCK_NB) != 0) {
		fprintf(stderr, "drilldyn: %s: %s\n", path,
			fd >= 0 && errno == EWOULDBLOCK
				? "another drilldyn server is using this data directory"
				: strerror(errno));
		if (fd >= 0)
			close(fd);
		fd = -1;
		goto out;
	}
	snprintf(path, sizeof path, "%s/uploads", cfg->data_dir);
	main_clean_uploads(path);
out:
	return fd;
}

/* This process's lease owner id, host:pid:random (unique among nodes and restarts). */
static void main_owner(char *owner, size_t cap)
{
	char host[64];
	unsigned char rnd[4] = {0};
	if (gethostname(host, sizeof host) != 0)
		snprintf(host, sizeof host, "%s", "localhost");
	host[sizeof host - 1] = '\0';
	if (getrandom(rnd, sizeof rnd, 0) != (ssize_t)sizeof rnd)
		memset(rnd, 0, sizeof rnd);
	snprintf(owner, cap, "%s:%d:%02x%02x%02x%02x", host, (int)getpid(), rnd[0], rnd[1],
		 rnd[2], rnd[3]);
}

/* OpenBLAS, when it is the BLAS linked in (weak: absent otherwise). */
extern void openblas_set_num_threads(int n) __attribute__((weak));

int main(int argc, char **argv)
{
	int result = 1;
	srv_config cfg;
	char err[512];
	char owner[128];
	int lock_fd = -1;
	store *st = NULL;
	srv_waiters *waiters = NULL;
	srv_workers *ws = NULL;
	srv_http *http = NULL;
	srv_pruner *pruner = NULL;
	sigset_t stop_sigs;
	int sig = 0, port = 0, requeued = 0;

	if (argc > 1 && strcmp(argv[1], "--job-worker") == 0)
		return srv_worker_exec_main(argc, argv);
	if (argc > 1 && strcmp(argv[1], "prune") == 0)
		return srv_prune_main(argc, argv);
	if (argc > 1 && (strcmp(argv[1], "keys") == 0 || strcmp(argv[1], "backup") == 0 ||
			 strcmp(argv[1], "check") == 0))
		return srv_admin_main(argc, argv);
	srv_config_defaults(&cfg);
	int rc = srv_config_from_args(&cfg, argc, argv, err, sizeof err);
	if (rc != 0) {
		if (rc < 0)
			fprintf(stderr, "drilldyn: %s\n", err);
		return rc > 0 ? 0 : 2;
	}
	/* Parallelism is across jobs (one worker process each); a BLAS thread pool per job
	 * would oversubscribe the cores, and idle BLAS threads in the parent are one more
	 * thing a fork has to get right. */
	if (openblas_set_num_threads)
		openblas_set_num_threads(1);
	/* every thread inherits this mask, so only sigwait below sees SIGTERM/SIGINT */
	sigemptyset(&stop_sigs);
	sigaddset(&stop_sigs, SIGTERM);
	sigaddset(&stop_sigs, SIGINT);
	pthread_sigmask(SIG_BLOCK, &stop_sigs, NULL);
	signal(SIGPIPE, SIG_IGN);

	if ((lock_fd = main_data_dir(&cfg)) < 0)
		goto out;
	if (store_open_url(cfg.store_url, cfg.data_dir, &st, err, sizeof err) != STORE_OK) {
		fprintf(stderr, "drilldyn: %s\n", err);
		goto out;
	}
	main_owner(owner, sizeof owner);
	/* we hold the lock, so running jobs belong to a server that is gone (a shared store
	 * leaves other nodes' jobs alone: their leases say whether they are alive) */
	if (store_requeue_orphans(st, owner, &requeued) != STORE_OK) {
		fprintf(stderr, "drilldyn: cannot recover running jobs\n");
		goto out;
	}
	main_static_dir(&cfg);
	srv_static_load(cfg.static_dir);
	if (srv_waiters_alloc(&waiters) != 0 ||
	    srv_workers_start(&ws, st, &cfg, owner, waiters) != 0) {
		fprintf(stderr, "drilldyn: cannot start workers\n");
		goto out;
	}
	main_events ev = {waiters, ws};
	if (store_listen(st, main_on_event, &ev) != STORE_OK) {
		fprintf(stderr, "drilldyn: cannot listen for other nodes' events\n");
		goto out;
	}
	if (srv_http_start(&http, &cfg, st, ws, waiters, &port, err, sizeof err) != 0) {
		fprintf(stderr, "drilldyn: %s\n", err);
		goto out;
	}
	/* retention: a prune now and hourly (retain_days, retain_max_bytes) */
	if (srv_pruner_start(&pruner, st, &cfg) != 0) {
		fprintf(stderr, "drilldyn: cannot start the pruner\n");
		goto out;
	}
	/* logged before the listening line: whoever reads that line finds the log complete */
	srv_log("server", "status=started version=%s port=%d workers=%d data=\"%s\" store=%s "
		"owner=%s requeued=%d", api_version(), port, cfg.workers, cfg.data_dir,
		store_backend_name(st), owner, requeued);
	int v6 = strchr(cfg.listen_host, ':') != NULL;
	printf("listening on http://%s%s%s:%d\n", v6 ? "[" : "", cfg.listen_host, v6 ? "]" : "",
	       port);
	fflush(stdout);

	while (sigwait(&stop_sigs, &sig) != 0)
		;
	srv_log("server", "status=stopping signal=%d running=%d", sig, srv_workers_running(ws));
	srv_http_drain(http);
	srv_pruner_stop(pruner);
	pruner = NULL;
	store_listen(st, NULL, NULL); /* before the workers it wakes are gone */
	srv_workers_stop(ws, cfg.drain_s);
	ws = NULL;
	result = 0;
out:
	if (st)
		store_listen(st, NULL, NULL);
	srv_pruner_stop(pruner);
	srv_http_stop(http);
	srv_workers_stop(ws, 0);
	srv_waiters_free(waiters);
	store_close(st);
	if (lock_fd >= 0)
		close(lock_fd);
	if (result == 0)
		srv_log("server", "status=stopped");
	return result;
}
