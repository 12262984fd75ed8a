/* server/prune.c: the retention policy (issue 19): retain_days and retain_max_bytes applied
 * by store_prune and to the upload files, hourly (and at start) in the server, and as
 * `drilldyn prune [--data DIR | --store URL] [--config FILE] [--dry-run]` by an operator. */
#include "srv.h"

#include <dirent.h>
#include <errno.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

/* Everything the server's prunes have removed (the drilldyn_pruned_total counter). */
static atomic_ullong prune_removed[3]; /* jobs, batches, uploads */

unsigned long long srv_pruned_total(int what)
{
	return what >= 0 && what < 3 ? atomic_load(&prune_removed[what]) : 0;
}

typedef struct {
	void (*each)(void *ctx, const char *what, const char *id);
	void *ctx;
	const char *uploads_dir;
	int dry_run;
	long long n;
} prune_run;

static void prune_count(const char *what)
{
	int i = strcmp(what, "job") == 0 ? 0 : strcmp(what, "batch") == 0 ? 1 : 2;
	atomic_fetch_add(&prune_removed[i], 1);
}

/* store_prune's report of one removal: an upload's file goes with its record. */
static void prune_each(void *ctx, const char *what, const char *id)
{
	prune_run *p = ctx;
	char path[SRV_MAX_FSPATH + 96];
	p->n++;
	if (!p->dry_run)
		prune_count(what);
	if (!p->dry_run && strcmp(what, "upload") == 0 && p->uploads_dir &&
	    snprintf(path, sizeof path, "%s/%s", p->uploads_dir, id) < (int)sizeof path)
		unlink(path);
	if (p->each)
		p->each(p->ctx, what, id);
}

/* 1 when name is an upload's (64 lowercase hex digits). */
static int prune_upload_name(const char *name)
{
	return strlen(name) == 64 && strspn(name, "0123456789abcdef") == 64;
}

/* Upload files older than before_ms (by mtime) that no job names and that the store kept
 * no record of (uploads made before owners were recorded, or on an auth-off server). */
static int prune_upload_files(store *st, prune_run *p, long long before_ms)
{
	DIR *d = p->uploads_dir ? opendir(p->uploads_dir) : NULL;
	struct dirent *e;
	struct stat sb;
	char path[SRV_MAX_FSPATH + 96];
	int result = 0;
	if (!d)
		return 0; /* no uploads folder (a shared store read from elsewhere): nothing */
	while ((e = readdir(d)) != NULL) {
		if (!prune_upload_name(e->d_name) ||
		    snprintf(path, sizeof path, "%s/%s", p->uploads_dir, e->d_name) >= (int)sizeof path ||
		    stat(path, &sb) != 0 || (long long)sb.st_mtime * 1000 >= before_ms)
			continue;
		int rc = store_upload_referenced(st, e->d_name);
		if (rc == STORE_OK)
			continue;
		if (rc != STORE_ENOTFOUND) {
			result = -1;
			break;
		}
		if (!p->dry_run && unlink(path) != 0)
			continue;
		p->n++;
		if (!p->dry_run)
			prune_count("upload");
		if (p->each)
			p->each(p->ctx, "upload", e->d_name);
	}
	closedir(d);
	return result;
}

int srv_prune(store *st, const srv_config *cfg, const char *uploads_dir, int dry_run,
	      void (*each)(void *ctx, const char *what, const char *id), void *ctx,
	      long long *removed, char *err, size_t errlen)
{
	int result = -1;
	prune_run p = {each, ctx, uploads_dir, dry_run, 0};
	store_prune_report r;
	long long cutoff = cfg->retain_days > 0
			       ? srv_now_ms() - (long long)cfg->retain_days * 86400000LL
			       : 0;
	store_prune_opts o = {.older_than_ms = cutoff,
			      .max_bytes = (long long)cfg->retain_max_bytes,
			      .uploads_before_ms = cutoff,
			      .dry_run = dry_run,
			      .each = prune_each,
			      .ctx = &p};
	*removed = 0;
	if (!cutoff && !o.max_bytes) {
		result = 0; /* keep everything for ever */
		goto out;
	}
	int rc = store_prune(st, &o, &r);
	if (rc != STORE_OK) {
		snprintf(err, errlen, "prune: %s", store_strerror(rc));
		goto out;
	}
	if (cutoff && prune_upload_files(st, &p, cutoff) != 0) {
		snprintf(err, errlen, "prune: cannot check the uploads against the jobs");
		goto out;
	}
	srv_log("prune", "jobs=%lld batches=%lld uploads=%lld live_bytes=%lld->%lld dry_run=%d",
		r.jobs, r.batches, p.n - r.jobs - r.batches, r.bytes_before, r.bytes_after,
		dry_run);
	result = 0;
out:
	*removed = p.n;
	return result;
}

/* ---- The server's periodic prune ------------------------------------------------------ */
struct srv_pruner {
	store *st;
	const srv_config *cfg;
	char uploads_dir[SRV_MAX_FSPATH + 16];
	pthread_t thread;
	pthread_mutex_t lock;
	pthread_cond_t cond;
	int stop;
};

static void *pruner_main(void *arg)
{
	srv_pruner *pr = arg;
	char err[256];
	long long n = 0;
	pthread_mutex_lock(&pr->lock);
	while (!pr->stop) {
		pthread_mutex_unlock(&pr->lock);
		if (srv_prune(pr->st, pr->cfg, pr->uploads_dir, 0, NULL, NULL, &n, err, sizeof err) != 0)
			srv_log("prune", "status=failed error=\"%s\"", err);
		pthread_mutex_lock(&pr->lock);
		struct timespec until;
		clock_gettime(CLOCK_REALTIME, &until);
		until.tv_sec += SRV_PRUNE_INTERVAL_S;
		while (!pr->stop && pthread_cond_timedwait(&pr->cond, &pr->lock, &until) != ETIMEDOUT)
			;
	}
	pthread_mutex_unlock(&pr->lock);
	return NULL;
}

int srv_pruner_start(srv_pruner **out, store *st, const srv_config *cfg)
{
	srv_pruner *pr = calloc(1, sizeof *pr);
	*out = NULL;
	if (!pr)
		return -1;
	pr->st = st;
	pr->cfg = cfg;
	snprintf(pr->uploads_dir, sizeof pr->uploads_dir, "%s/uploads", cfg->data_dir);
	pthread_mutex_init(&pr->lock, NULL);
	pthread_cond_init(&pr->cond, NULL);
	if (pthread_create(&pr->thread, NULL, pruner_main, pr) != 0) {
		pthread_mutex_destroy(&pr->lock);
		pthread_cond_destroy(&pr->cond);
		free(pr);
		return -1;
	}
	*out = pr;
	return 0;
}

void srv_pruner_stop(srv_pruner *pr)
{
	if (!pr)
		return;
	pthread_mutex_lock(&pr->lock);
	pr->stop = 1;
	pthread_cond_signal(&pr->cond);
	pthread_mutex_unlock(&pr->lock);
	pthread_join(pr->thread, NULL);
	pthread_mutex_destroy(&pr->lock);
	pthread_cond_destroy(&pr->cond);
	free(pr);
}

/* ---- drilldyn prune ------------------------------------------------------------------- */
static void prune_print(void *ctx, const char *what, const char *id)
{
	printf("%s%s %s\n", *(int *)ctx ? "would remove " : "removed ", what, id);
}

int srv_prune_main(int argc, char **argv)
{
	srv_config cfg;
	char err[512], uploads[SRV_MAX_FSPATH + 16];
	int dry_run = 0, result = 1;
	long long n = 0;
	store *st = NULL;
	srv_config_defaults(&cfg);
	for (int i = 2; i < argc; i++) {
		const char *a = argv[i];
		int more = i + 1 < argc;
		if (strcmp(a, "--dry-run") == 0) {
			dry_run = 1;
		} else if ((strcmp(a, "--data") == 0 || strcmp(a, "--store") == 0 ||
			    strcmp(a, "--config") == 0 || strcmp(a, "--retain-days") == 0 ||
			    strcmp(a, "--retain-max-bytes") == 0) && more) {
			const char *v = argv[++i];
			int rc = strcmp(a, "--config") == 0
					 ? srv_config_load(&cfg, v, err, sizeof err)
					 : srv_config_set(&cfg, a + 2, v, err, sizeof err);
			if (rc != 0) {
				fprintf(stderr, "drilldyn: %s\n", err);
				return 2;
			}
		} else {
			fprintf(stderr, "usage: drilldyn prune [--data DIR | --store URL] [--config FILE]\n"
					"                      [--retain-days N] [--retain-max-bytes SIZE] "
					"[--dry-run]\n");
			return 2;
		}
	}
	if (store_open_url(cfg.store_url, cfg.data_dir, &st, err, sizeof err) != STORE_OK) {
		fprintf(stderr, "drilldyn: %s\n", err);
		goto out;
	}
	snprintf(uploads, sizeof uploads, "%s/uploads", cfg.data_dir);
	if (srv_prune(st, &cfg, uploads, dry_run, prune_print, &dry_run, &n, err, sizeof err) != 0) {
		fprintf(stderr, "drilldyn: %s\n", err);
		goto out;
	}
	printf("%s %lld (retain_days %d, retain_max_bytes %llu)\n",
	       dry_run ? "would remove" : "removed", n, cfg.retain_days, cfg.retain_max_bytes);
	result = 0;
out:
	store_close(st);
	return result;
}
