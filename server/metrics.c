/* server/metrics.c: /metrics in the Prometheus text format 0.0.4: requests by status, a
 * latency histogram, jobs by state, workers, cache hits, batches, auth failures, rates. */
#include "http_int.h"

#include <stdio.h>
#include <stdlib.h>

/* Request latency histogram bounds (s) of /metrics. */
static const double http_lat_bounds[] = {0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10};
_Static_assert(sizeof http_lat_bounds / sizeof http_lat_bounds[0] == HTTP_NLAT,
	       "HTTP_NLAT counts the latency bounds");

void http_metrics_observe(srv_http *h, int status, double secs)
{
	if (status >= 100 && status < 600)
		atomic_fetch_add(&h->by_status[status], 1);
	int b = 0;
	while (b < HTTP_NLAT && secs > http_lat_bounds[b])
		b++;
	atomic_fetch_add(&h->lat_bucket[b], 1);
	atomic_fetch_add(&h->lat_sum_us, (unsigned long long)(secs * 1e6));
}

enum MHD_Result http_metrics(struct MHD_Connection *c, req *q)
{
	srv_http *h = q->h;
	long long n[JOB_NSTATES];
	char *buf = NULL;
	size_t len = 0;
	FILE *f = open_memstream(&buf, &len);
	if (!f)
		return http_json(c, q, 500, NULL);
	fputs("# HELP drilldyn_http_requests_total HTTP requests answered, by status.\n"
	      "# TYPE drilldyn_http_requests_total counter\n", f);
	for (int s = 100; s < 600; s++) {
		unsigned long long v = atomic_load(&h->by_status[s]);
		if (v)
			fprintf(f, "drilldyn_http_requests_total{code=\"%d\"} %llu\n", s, v);
	}
	fputs("# HELP drilldyn_http_request_duration_seconds Time from a request's first byte to "
	      "its answer.\n# TYPE drilldyn_http_request_duration_seconds histogram\n", f);
	unsigned long long cum = 0;
	for (int b = 0; b <= HTTP_NLAT; b++) {
		cum += atomic_load(&h->lat_bucket[b]);
		if (b < HTTP_NLAT)
			fprintf(f, "drilldyn_http_request_duration_seconds_bucket{le=\"%g\"} %llu\n",
				http_lat_bounds[b], cum);
		else
			fprintf(f, "drilldyn_http_request_duration_seconds_bucket{le=\"+Inf\"} %llu\n", cum);
	}
	fprintf(f, "drilldyn_http_request_duration_seconds_sum %.6f\n",
		1e-6 * (double)atomic_load(&h->lat_sum_us));
	fprintf(f, "drilldyn_http_request_duration_seconds_count %llu\n", cum);
	if (store_counts(h->st, n) == STORE_OK) {
		fputs("# HELP drilldyn_jobs Jobs in the store, by state.\n# TYPE drilldyn_jobs gauge\n", f);
		for (int s = 0; s < JOB_NSTATES; s++)
			fprintf(f, "drilldyn_jobs{state=\"%s\"} %lld\n", store_state_name(s), n[s]);
		fprintf(f, "# HELP drilldyn_queue_depth Jobs waiting for a worker.\n"
			   "# TYPE drilldyn_queue_depth gauge\ndrilldyn_queue_depth %lld\n", n[JOB_QUEUED]);
	}
	long long bytes = 0;
	if (store_size(h->st, &bytes) == STORE_OK)
		fprintf(f, "# HELP drilldyn_store_bytes Bytes the job store takes on disk (SQLite: "
			   "the database file and its WAL; PostgreSQL: the database).\n"
			   "# TYPE drilldyn_store_bytes gauge\ndrilldyn_store_bytes %lld\n", bytes);
	fprintf(f, "# HELP drilldyn_pruned_total Jobs, batches and uploads the retention policy "
		   "removed (retain_days, retain_max_bytes).\n# TYPE drilldyn_pruned_total counter\n"
		   "drilldyn_pruned_total{what=\"job\"} %llu\ndrilldyn_pruned_total{what=\"batch\"} "
		   "%llu\ndrilldyn_pruned_total{what=\"upload\"} %llu\n",
		srv_pruned_total(0), srv_pruned_total(1), srv_pruned_total(2));
	fprintf(f, "# HELP drilldyn_workers_busy Worker processes running a job now.\n"
		   "# TYPE drilldyn_workers_busy gauge\ndrilldyn_workers_busy %d\n"
		   "# HELP drilldyn_workers Worker slots.\n# TYPE drilldyn_workers gauge\n"
		   "drilldyn_workers %d\n",
		srv_workers_running(h->ws), h->cfg->workers);
	fprintf(f, "# HELP drilldyn_cache_hits_total Submissions answered with an existing job "
		   "(single jobs and batch cases).\n# TYPE drilldyn_cache_hits_total counter\n"
		   "drilldyn_cache_hits_total %llu\n"
		   "# HELP drilldyn_jobs_submitted_total New jobs queued (single jobs and batch "
		   "cases).\n# TYPE drilldyn_jobs_submitted_total counter\n"
		   "drilldyn_jobs_submitted_total %llu\n"
		   "# HELP drilldyn_batches_total Batches accepted.\n"
		   "# TYPE drilldyn_batches_total counter\ndrilldyn_batches_total %llu\n"
		   "# HELP drilldyn_auth_failures_total Requests refused 401.\n"
		   "# TYPE drilldyn_auth_failures_total counter\ndrilldyn_auth_failures_total %llu\n"
		   "# HELP drilldyn_rate_limited_total Requests refused 429 for their key's rate.\n"
		   "# TYPE drilldyn_rate_limited_total counter\ndrilldyn_rate_limited_total %llu\n",
		atomic_load(&h->cache_hits), atomic_load(&h->jobs_new), atomic_load(&h->batches),
		atomic_load(&h->auth_failures), atomic_load(&h->rate_limited));
	if (fclose(f) != 0) {
		free(buf);
		return http_json(c, q, 500, NULL);
	}
	return http_send(c, q, 200, "text/plain; version=0.0.4; charset=utf-8", buf, len,
			 MHD_RESPMEM_MUST_FREE, NULL);
}
