/* bench/bench_store.c: claims + commits per second of a store backend (store.h), the
 * store's own cost of a job without any numerics. Usage: bench_store sqlite|postgresql://...
 * DIR [N]. Queues N jobs, then one thread claims and finishes them (succeeded, a small
 * result), timed; prints one line. */
#include "store.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now_s(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

int main(int argc, char **argv)
{
	store *st = NULL;
	char err[512];
	int n = argc > 3 ? (int)strtol(argv[3], NULL, 10) : 2000;
	if (argc < 3 || n < 1) {
		fprintf(stderr, "usage: bench_store sqlite|postgresql://... DIR [N]\n");
		return 2;
	}
	if (store_open_url(argv[1], argv[2], &st, err, sizeof err) != STORE_OK) {
		fprintf(stderr, "bench_store: %s\n", err);
		return 1;
	}
	double t0 = now_s();
	for (int i = 0; i < n; i++) {
		char key[64];
		store_job j;
		int ex;
		snprintf(key, sizeof key, "bench-%d-%ld", i, (long)time(NULL));
		store_job_submit(st, "modal.axial", key, "{\"bench\":true}", NULL, n + 1, &j, &ex);
		store_job_clear(&j);
	}
	double t1 = now_s();
	int done = 0;
	store_job j;
	while (store_job_claim(st, "bench", 30, &j) == STORE_OK) {
		done += store_job_finish(st, j.id, "bench", JOB_SUCCEEDED, "{\"modes\":[1.194]}", NULL,
					 NULL, NULL) == STORE_OK;
		store_job_clear(&j);
	}
	double t2 = now_s();
	printf("store %-10s %6d jobs: submits %8.0f/s, claims+commits %8.0f/s\n",
	       store_backend_name(st), done, n / (t1 - t0), done / (t2 - t1));
	store_close(st);
	return done == n ? 0 : 1;
}
