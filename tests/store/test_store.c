/* tests/store/test_store.c: the store conformance suite: the same checks of store.h
 * against either backend. Usage: test_store sqlite DIR | test_store postgresql://... DIR
 * (DIR: a new empty scratch folder; a PostgreSQL database must be empty). Each check is a
 * TAP-like line prefixed with the backend's name. */
#include "store.h"

#include <nettle/sha2.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "check.h"

static const char *url, *dir;
static char be[16]; /* "sqlite" or "postgresql" */

static int open_store(store **st)
{
	char err[512];
	int rc = store_open_url(url, dir, st, err, sizeof err);
	if (rc != STORE_OK)
		fprintf(stderr, "open: %s\n", err);
	return rc;
}

static void sleep_ms(int ms)
{
	struct timespec ts = {ms / 1000, (long)(ms % 1000) * 1000000L};
	nanosleep(&ts, NULL);
}

/* ---- Migrations: three handles opening a fresh store at once migrate it once ---------- */
static void *open_thread(void *arg)
{
	store **st = arg;
	if (open_store(st) != STORE_OK)
		*st = NULL;
	return NULL;
}

static void test_migrations(void)
{
	pthread_t t[3];
	store *st[3] = {NULL, NULL, NULL};
	for (int i = 0; i < 3; i++)
		pthread_create(&t[i], NULL, open_thread, &st[i]);
	for (int i = 0; i < 3; i++)
		pthread_join(t[i], NULL);
	CHECK(st[0] && st[1] && st[2], "%s: three handles opening a fresh store at once all open", be);
	for (int i = 0; i < 3; i++) {
		char msg[256] = "";
		if (st[i])
			CHECK(store_integrity(st[i], msg, sizeof msg) == STORE_OK,
			      "%s: handle %d: schema and integrity check: %s", be, i, msg);
		store_close(st[i]);
	}
	store *again = NULL;
	CHECK(open_store(&again) == STORE_OK, "%s: an already migrated store opens again", be);
	CHECK(again && strcmp(store_backend_name(again), be) == 0, "%s: the backend names itself", be);
	store_close(again);
}

/* ---- Submit, cache key, queue cap --------------------------------------------------------- */
static void test_submit(store *st)
{
	store_job a, b, c;
	int ex = -1;
	int rc = store_job_submit(st, "modal.axial", "key-submit-1", "{\"n\":1}", "first", 10, &a, &ex);
	CHECK(rc == STORE_OK && ex == 0 && a.state == JOB_QUEUED && a.id[0] == 'j' &&
		      strlen(a.id) == 25 && a.canonical && strcmp(a.canonical, "{\"n\":1}") == 0 &&
		      a.label && strcmp(a.label, "first") == 0 && a.created_ms > 1.7e12,
	      "%s: submit queues a new job with its fields (rc %d, id %s)", be, rc, a.id);
	rc = store_job_submit(st, "modal.axial", "key-submit-1", "{\"n\":1}", NULL, 10, &b, &ex);
	CHECK(rc == STORE_OK && ex == 1 && strcmp(a.id, b.id) == 0,
	      "%s: the same cache key answers the existing job", be);
	rc = store_job_find_by_key(st, "key-submit-1", &c);
	CHECK(rc == STORE_OK && strcmp(c.id, a.id) == 0, "%s: find_by_key", be);
	store_job_clear(&c);
	rc = store_job_get(st, a.id, &c);
	CHECK(rc == STORE_OK && c.attempts == 0 && strcmp(c.kind, "modal.axial") == 0, "%s: get", be);
	store_job_clear(&c);
	CHECK(store_job_get(st, "jnosuchjob", &c) == STORE_ENOTFOUND, "%s: get of no job: ENOTFOUND", be);
	store_job_clear(&b);
	rc = store_job_submit(st, "modal.torsional", "key-submit-2", "{\"n\":2}", NULL, 2, &b, &ex);
	CHECK(rc == STORE_OK && ex == 0, "%s: a second key is a second job", be);
	store_job_clear(&b);
	rc = store_job_submit(st, "modal.axial", "key-submit-3", "{\"n\":3}", NULL, 2, &b, &ex);
	CHECK(rc == STORE_EFULL, "%s: queue_max 2 with 2 queued: EFULL (rc %d)", be, rc);
	store_job_clear(&b);

	store_job *jobs = NULL;
	int n = 0;
	rc = store_job_list(st, NULL, -1, NULL, 10, &jobs, &n);
	CHECK(rc == STORE_OK && n == 2 && strcmp(jobs[1].id, a.id) == 0 && !jobs[0].canonical,
	      "%s: list, newest first, without canonical (n %d)", be, n);
	store_job_list_free(jobs, n);
	rc = store_job_list(st, "modal.axial", JOB_QUEUED, NULL, 10, &jobs, &n);
	CHECK(rc == STORE_OK && n == 1, "%s: list filtered by kind and state", be);
	store_job_list_free(jobs, n);
	store_job_list(st, NULL, -1, NULL, 1, &jobs, &n);
	char before[40];
	snprintf(before, sizeof before, "%s", n == 1 ? jobs[0].id : "");
	store_job_list_free(jobs, n);
	rc = store_job_list(st, NULL, -1, before, 10, &jobs, &n);
	CHECK(rc == STORE_OK && n == 1 && strcmp(jobs[0].id, a.id) == 0, "%s: list before a job", be);
	store_job_list_free(jobs, n);
	CHECK(store_job_list(st, NULL, -1, "jnosuch", 10, &jobs, &n) == STORE_ENOTFOUND,
	      "%s: list before no job: ENOTFOUND", be);
	store_job_clear(&a);
}

/* Claims and finishes every queued job (test cleanup between sections). */
static void drain(store *st)
{
	store_job j;
	while (store_job_claim(st, "drainer", 30, &j) == STORE_OK) {
		store_job_finish(st, j.id, "drainer", JOB_FAILED, NULL, NULL, "test", "drained");
		store_job_clear(&j);
	}
}

/* ---- Claim, renew, progress, finish, result, cache of a succeeded job -------------------- */
static void test_claim_finish(store *st)
{
	store_job j, k;
	int ex;
	drain(st);
	store_job_submit(st, "modal.axial", "key-claim-1", "{\"c\":1}", NULL, 10, &k, &ex);
	int rc = store_job_claim(st, "node-a:1", 30, &j);
	CHECK(rc == STORE_OK && strcmp(j.id, k.id) == 0 && j.state == JOB_RUNNING && j.attempts == 1 &&
		      j.started_ms > 0 && j.canonical && strcmp(j.canonical, "{\"c\":1}") == 0,
	      "%s: claim leases the queued job with its canonical request", be);
	store_job none;
	CHECK(store_job_claim(st, "node-b:1", 30, &none) == STORE_ENOTFOUND,
	      "%s: nothing more to claim: ENOTFOUND", be);
	CHECK(store_job_renew(st, j.id, "node-b:1", 30) == STORE_ECONFLICT,
	      "%s: renew by another owner: ECONFLICT", be);
	CHECK(store_job_renew(st, j.id, "node-a:1", 30) == STORE_OK, "%s: renew by the owner", be);
	CHECK(store_job_progress(st, j.id, "node-a:1", 0.625) == STORE_OK, "%s: progress", be);
	store_job g;
	store_job_get(st, j.id, &g);
	CHECK_ABS(g.progress, 0.625, 1e-12, "progress stored");
	store_job_clear(&g);
	CHECK(store_job_finish(st, j.id, "node-b:1", JOB_SUCCEEDED, "{}", NULL, NULL, NULL) ==
		      STORE_ECONFLICT,
	      "%s: finish by another owner: ECONFLICT", be);
	rc = store_job_finish(st, j.id, "node-a:1", JOB_SUCCEEDED, "{\"hz\":[1.194]}", "{\"f1\":1.194}",
			      NULL, NULL);
	CHECK(rc == STORE_OK, "%s: finish succeeded", be);
	char *json = NULL;
	rc = store_result_get(st, j.id, &json);
	CHECK(rc == STORE_OK && json && strcmp(json, "{\"hz\":[1.194]}") == 0, "%s: result_get", be);
	free(json);
	store_job again;
	rc = store_job_submit(st, "modal.axial", "key-claim-1", "{\"c\":1}", NULL, 10, &again, &ex);
	CHECK(rc == STORE_OK && ex == 1 && again.state == JOB_SUCCEEDED && again.progress == 1 &&
		      strcmp(again.id, j.id) == 0,
	      "%s: the same request again answers the succeeded job (cached)", be);
	store_job_clear(&again);
	long long counts[JOB_NSTATES];
	CHECK(store_counts(st, counts) == STORE_OK && counts[JOB_SUCCEEDED] == 1 &&
		      counts[JOB_RUNNING] == 0,
	      "%s: counts", be);
	CHECK(store_result_get(st, "jnosuch", &json) == STORE_ENOTFOUND, "%s: no result: ENOTFOUND", be);
	store_job_clear(&j);
	store_job_clear(&k);
}

/* ---- Lease expiry, requeue, cancel ----------------------------------------------------- */
static void test_leases(store *st)
{
	store_job j, k;
	int ex, requeued = -1, failed = -1;
	drain(st);
	store_job_submit(st, "modal.axial", "key-lease-1", "{\"l\":1}", NULL, 10, &k, &ex);
	store_job_claim(st, "dead-node", 0, &j); /* a lease of 0 s: expired at once */
	sleep_ms(30);
	int rc = store_requeue_expired(st, 2, &requeued, &failed);
	CHECK(rc == STORE_OK && requeued == 1 && failed == 0,
	      "%s: an expired lease goes back to the queue (requeued %d failed %d)", be, requeued,
	      failed);
	CHECK(store_job_finish(st, j.id, "dead-node", JOB_SUCCEEDED, "{}", NULL, NULL, NULL) ==
		      STORE_ECONFLICT,
	      "%s: the owner of an expired, requeued lease cannot finish", be);
	store_job_clear(&j);
	rc = store_job_claim(st, "node-c", 0, &j);
	CHECK(rc == STORE_OK && j.attempts == 2 && strcmp(j.id, k.id) == 0,
	      "%s: another node takes it over (attempt 2)", be);
	sleep_ms(30);
	store_requeue_expired(st, 2, &requeued, &failed);
	store_job g;
	store_job_get(st, k.id, &g);
	CHECK(requeued == 0 && failed == 1 && g.state == JOB_FAILED &&
		      strcmp(g.error_code, "worker_lost") == 0,
	      "%s: expired again at max_attempts: failed worker_lost", be);
	store_job_clear(&g);
	store_job_clear(&j);
	store_job_clear(&k);

	store_job_submit(st, "modal.axial", "key-lease-2", "{\"l\":2}", NULL, 10, &k, &ex);
	store_job_claim(st, "node-a", 30, &j);
	CHECK(store_job_requeue(st, j.id, "node-a", 0) == STORE_OK, "%s: requeue by its owner", be);
	store_job_get(st, k.id, &g);
	CHECK(g.state == JOB_QUEUED && g.attempts == 0, "%s: requeue without counting the attempt", be);
	store_job_clear(&g);
	CHECK(store_job_requeue(st, j.id, "node-a", 0) == STORE_ECONFLICT,
	      "%s: requeue of a job not running: ECONFLICT", be);
	store_job_clear(&j);
	int prev = -2;
	CHECK(store_job_cancel(st, k.id, &prev) == STORE_OK && prev == JOB_QUEUED,
	      "%s: cancel a queued job", be);
	CHECK(store_job_cancel(st, k.id, &prev) == STORE_ECONFLICT && prev == JOB_CANCELLED,
	      "%s: cancel of a cancelled job: ECONFLICT", be);
	CHECK(store_job_cancel(st, "jnosuch", &prev) == STORE_ENOTFOUND, "%s: cancel of no job", be);
	store_job_clear(&k);
	store_job_submit(st, "modal.axial", "key-lease-3", "{\"l\":3}", NULL, 10, &k, &ex);
	store_job_claim(st, "node-a", 30, &j);
	CHECK(store_job_cancel(st, k.id, &prev) == STORE_OK && prev == JOB_RUNNING,
	      "%s: cancel a running job", be);
	CHECK(store_job_renew(st, j.id, "node-a", 30) == STORE_ECONFLICT,
	      "%s: its worker's next renew sees the lease lost", be);
	store_job_clear(&j);
	store_job_clear(&k);
}

/* ---- Batches and fair claiming ----------------------------------------------------------- */
static void test_batches(store *st)
{
	store_job done, j;
	int ex;
	drain(st);
	store_job_submit(st, "modal.axial", "key-batch-done", "{}", NULL, 10, &done, &ex);
	store_job_claim(st, "n", 30, &j);
	store_job_finish(st, j.id, "n", JOB_SUCCEEDED, "{\"r\":1}", "{\"h\":2}", NULL, NULL);
	store_job_clear(&j);
	store_batch_case cs[4] = {
		{"modal.axial", "key-batch-done", "{}", NULL, "{\"x\":1}", 0},
		{"modal.axial", "key-batch-b", "{\"b\":1}", "bee", "{\"x\":2}", 0},
		{"modal.axial", "key-batch-b", "{\"b\":1}", "bee", "{\"x\":3}", 0},
		{"modal.axial", "key-batch-c", "{\"c\":1}", NULL, NULL, 0},
	};
	char id[40];
	int n_new = -1, n_cached = -1;
	int rc = store_batch_submit(st, "sweep", "[\"x\"]", cs, 4, 100, id, &n_new, &n_cached);
	CHECK(rc == STORE_OK && id[0] == 'b' && n_new == 2 && n_cached == 2,
	      "%s: batch: a succeeded key and a repeated case are cached (new %d cached %d)", be,
	      n_new, n_cached);
	store_batch b;
	store_batch_item *items = NULL;
	int n = 0;
	rc = store_batch_get(st, id, &b, &items, &n);
	CHECK(rc == STORE_OK && n == 4 && b.n_cases == 4 && b.label && strcmp(b.label, "sweep") == 0 &&
		      items[0].cached && items[0].state == JOB_SUCCEEDED && items[0].headline &&
		      strcmp(items[0].headline, "{\"h\":2}") == 0 &&
		      strcmp(items[1].job_id, items[2].job_id) == 0 && !items[1].cached &&
		      items[2].cached && items[3].inputs == NULL && items[1].inputs &&
		      strcmp(items[1].inputs, "{\"x\":2}") == 0,
	      "%s: batch_get gives the cases in order with their jobs and headlines", be);
	store_batch_free(&b, items, n);
	char id2[40];
	rc = store_batch_submit(st, NULL, NULL, cs + 3, 1, 100, id2, &n_new, &n_cached);
	CHECK(rc == STORE_OK && n_new == 0 && n_cached == 1, "%s: a later batch shares queued jobs", be);
	store_batch_case big[3] = {
		{"modal.axial", "key-full-1", "{}", NULL, NULL, 0},
		{"modal.axial", "key-full-2", "{}", NULL, NULL, 0},
		{"modal.axial", "key-full-3", "{}", NULL, NULL, 0},
	};
	rc = store_batch_submit(st, NULL, NULL, big, 3, 4, id2, &n_new, &n_cached);
	CHECK(rc == STORE_EFULL && id2[0] == '\0', "%s: past batch_queue_max: EFULL, nothing in", be);
	CHECK(store_job_find_by_key(st, "key-full-1", &j) == STORE_ENOTFOUND,
	      "%s: a refused batch left no job", be);

	/* fair order: an interactive job submitted after the batch still runs next */
	store_job inter;
	store_job_submit(st, "modal.axial", "key-inter", "{}", NULL, 10, &inter, &ex);
	store_job c1, c2;
	store_job_claim(st, "fair", 30, &c1);
	store_job_claim(st, "fair", 30, &c2);
	CHECK((strcmp(c1.id, inter.id) == 0) != (strcmp(c2.id, inter.id) == 0),
	      "%s: interactive and batch jobs take turns", be);
	store_job_clear(&c1);
	store_job_clear(&c2);
	store_job_clear(&inter);
	store_batch_case more[2] = {
		{"modal.axial", "key-batch2-a", "{}", NULL, NULL, 0},
		{"modal.axial", "key-batch2-b", "{}", NULL, NULL, 0},
	};
	rc = store_batch_submit(st, NULL, NULL, more, 2, 100, id2, &n_new, &n_cached);
	int cancelled = -1;
	rc = store_batch_cancel(st, id2, &cancelled);
	CHECK(rc == STORE_OK && cancelled == 2,
	      "%s: batch_cancel cancels its queued jobs (%d)", be, cancelled);
	CHECK(store_batch_cancel(st, "bnosuch", &cancelled) == STORE_ENOTFOUND, "%s: no batch", be);
	CHECK(store_batch_get(st, "bnosuch", &b, &items, &n) == STORE_ENOTFOUND,
	      "%s: batch_get of no batch", be);
	store_job_clear(&done);
}

/* ---- Claim groups, group commit, error path -------------------------------------------- */

/* The labels of the jobs claimed into out[0..n), space-separated, appended to buf. */
static void claimed_labels(const store_job *out, int n, char *buf, size_t cap)
{
	for (int i = 0; i < n; i++) {
		size_t len = strlen(buf);
		snprintf(buf + len, cap - len, "%s%s", len ? " " : "", out[i].label ? out[i].label : "?");
	}
}

static void test_groups(store *st)
{
	store *h1 = NULL, *h2 = NULL;
	store_job out[8], j;
	int ex, n = -1;
	char id[40];
	int n_new, n_cached;
	drain(st);
	CHECK(store_job_claim_many(st, "grp", 30, 4, out, &n) == STORE_ENOTFOUND && n == 0,
	      "%s: claim_many with nothing queued: ENOTFOUND, n 0", be);
	/* batch A (3 cases), batch B (2), then two interactive jobs */
	store_batch_case a[3] = {{"modal.axial", "key-grp-a1", "{}", "a1", NULL, 0},
				 {"modal.axial", "key-grp-a2", "{}", "a2", NULL, 0},
				 {"modal.axial", "key-grp-a3", "{}", "a3", NULL, 0}};
	store_batch_case b[2] = {{"modal.axial", "key-grp-b1", "{}", "b1", NULL, 0},
				 {"modal.axial", "key-grp-b2", "{}", "b2", NULL, 0}};
	store_batch_submit(st, NULL, NULL, a, 3, 100, id, &n_new, &n_cached);
	store_batch_submit(st, NULL, NULL, b, 2, 100, id, &n_new, &n_cached);
	store_job_submit(st, "modal.axial", "key-grp-i1", "{}", "i1", 10, &j, &ex);
	store_job_clear(&j);
	store_job_submit(st, "modal.axial", "key-grp-i2", "{}", "i2", 10, &j, &ex);
	store_job_clear(&j);
	if (open_store(&h1) != STORE_OK || open_store(&h2) != STORE_OK) {
		CHECK(0, "%s: two fresh handles open", be);
		goto out;
	}
	/* fresh handles start at the interactive turn; worked by hand from store.h's rule:
	 * interactive, batch A, interactive, batch B, then the batches round-robin */
	const char *want = "i1 a1 i2 b1 a2 b2 a3";
	char got_many[128] = "", got_single[128] = "";
	int n1 = 0, n2 = 0, total = 0;
	int rc1 = store_job_claim_many(h1, "grp", 30, 3, out, &n1);
	claimed_labels(out, n1, got_many, sizeof got_many);
	int attempts_ok = 1, state_ok = 1;
	for (int i = 0; i < n1; i++) {
		attempts_ok &= out[i].attempts == 1;
		state_ok &= out[i].state == JOB_RUNNING && out[i].started_ms > 0;
		store_job_requeue(h1, out[i].id, "grp", 0);
		store_job_clear(&out[i]);
	}
	int rc2 = store_job_claim_many(h1, "grp", 30, 8, out, &n2);
	claimed_labels(out, n2, got_many, sizeof got_many);
	total = n1 + n2;
	for (int i = 0; i < n2; i++) {
		store_job_requeue(h1, out[i].id, "grp", 0);
		store_job_clear(&out[i]);
	}
	CHECK(rc1 == STORE_OK && n1 == 3 && attempts_ok && state_ok,
	      "%s: claim_many(3) claims 3 jobs, running, attempt 1 (rc %d n %d)", be, rc1, n1);
	/* a group of 3 then one of 8 (the requeued three are oldest again: claimed anew) */
	CHECK(rc2 == STORE_OK && n2 == 7 && total == 10,
	      "%s: a second group takes every queued job, at most max (n %d)", be, n2);
	/* PostgreSQL shares the turn among nodes (table claim_turn): h1's groups left it at
	 * the interactive side with batch A served last, so B comes before A; and two handles
	 * (two nodes) claiming by turns follow that one order. SQLite serves one node, and a
	 * fresh handle starts at the interactive turn with no batch served. */
	int shared = strcmp(be, "postgresql") == 0;
	if (shared)
		want = "i1 b1 i2 a1 b2 a2 a3";
	int ns = 0;
	while (ns < 7 && store_job_claim(shared && ns % 2 ? h1 : h2, "grp", 30, &out[ns]) == STORE_OK)
		ns++;
	claimed_labels(out, ns, got_single, sizeof got_single);
	for (int i = 0; i < ns; i++)
		store_job_clear(&out[i]);
	CHECK(strcmp(got_single, want) == 0, "%s: single claims in fair order%s: %s (want %s)", be,
	      shared ? ", two nodes claiming by turns" : "", got_single, want);
	/* h1's first group: i1 a1 i2; its second continues the turn (batch B next, then the
	 * requeued three in their places): b1 i1 a1 i2 b2 a2 a3 */
	char want_many[128];
	snprintf(want_many, sizeof want_many, "i1 a1 i2 b1 i1 a1 i2 b2 a2 a3");
	CHECK(strcmp(got_many, want_many) == 0,
	      "%s: claim_many keeps the fair order across groups: %s (want %s)", be, got_many,
	      want_many);
	drain(st);

	/* group commit: three claimed, one of them cancelled meanwhile */
	store_job_submit(st, "modal.axial", "key-gc-1", "{}", "gc1", 10, &j, &ex);
	store_job_clear(&j);
	store_job_submit(st, "modal.axial", "key-gc-2", "{}", "gc2", 10, &j, &ex);
	store_job_clear(&j);
	store_job_submit(st, "modal.axial", "key-gc-3", "{}", "gc3", 10, &j, &ex);
	store_job_clear(&j);
	n = 0;
	int rc = store_job_claim_many(st, "gc", 30, 3, out, &n);
	CHECK(rc == STORE_OK && n == 3, "%s: three claimed in one group (n %d)", be, n);
	if (n == 3) {
		int prev;
		store_job_cancel(st, out[1].id, &prev);
		store_finish f[3] = {
			{out[0].id, JOB_SUCCEEDED, "{\"r\":0}", "{\"h\":0}", NULL, NULL, -1},
			{out[1].id, JOB_SUCCEEDED, "{\"r\":1}", NULL, NULL, NULL, -1},
			{out[2].id, JOB_FAILED, NULL, NULL, "solver_failed", "no convergence", -1},
		};
		rc = store_job_finish_many(st, "gc", f, 3);
		CHECK(rc == STORE_OK && f[0].status == STORE_OK && f[1].status == STORE_ECONFLICT &&
			      f[2].status == STORE_OK,
		      "%s: finish_many commits the group; the cancelled job alone is ECONFLICT "
		      "(%d: %d %d %d)", be, rc, f[0].status, f[1].status, f[2].status);
		char *json = NULL;
		store_job g0, g1, g2;
		store_job_get(st, out[0].id, &g0);
		store_job_get(st, out[1].id, &g1);
		store_job_get(st, out[2].id, &g2);
		int r0 = store_result_get(st, out[0].id, &json);
		CHECK(r0 == STORE_OK && json && strcmp(json, "{\"r\":0}") == 0 &&
			      g0.state == JOB_SUCCEEDED && g1.state == JOB_CANCELLED &&
			      store_result_get(st, out[1].id, &json) == STORE_ENOTFOUND &&
			      g2.state == JOB_FAILED && strcmp(g2.error_code, "solver_failed") == 0 &&
			      g2.error_message && strcmp(g2.error_message, "no convergence") == 0,
		      "%s: finish_many stored each job's result or error; the cancelled one untouched",
		      be);
		free(json);
		store_finish again = {out[0].id, JOB_SUCCEEDED, "{}", NULL, NULL, NULL, -1};
		CHECK(store_job_finish_many(st, "gc", &again, 1) == STORE_OK &&
			      again.status == STORE_ECONFLICT,
		      "%s: finishing a finished job again: ECONFLICT for it", be);
		store_job_clear(&g0);
		store_job_clear(&g1);
		store_job_clear(&g2);
	}
	for (int i = 0; i < n; i++)
		store_job_clear(&out[i]);
	CHECK(store_job_finish_many(st, "gc", NULL, 0) == STORE_OK, "%s: finish_many of none", be);

	/* the store's size grows by a stored result: 256 kB of random hex digits, which no
	 * compression (PostgreSQL TOAST) takes below half (4 bits of entropy per 8-bit char) */
	long long size0 = -1, size1 = -1;
	int src = store_size(st, &size0);
	CHECK(src == STORE_OK && size0 > 0, "%s: store_size (%lld bytes)", be, size0);
	enum { BIG = 256 << 10 };
	char *bigres = malloc(BIG + 3);
	if (bigres) {
		unsigned x = 12345u;
		bigres[0] = '"';
		for (int i = 1; i <= BIG; i++) {
			x = x * 1103515245u + 12345u;
			bigres[i] = "0123456789abcdef"[(x >> 16) & 15];
		}
		bigres[BIG + 1] = '"';
		bigres[BIG + 2] = '\0';
		store_job_submit(st, "modal.axial", "key-size", "{}", NULL, 10, &j, &ex);
		store_job_clear(&j);
		store_job_claim(st, "sz", 30, &j);
		store_job_finish(st, j.id, "sz", JOB_SUCCEEDED, bigres, NULL, NULL, NULL);
		store_job_clear(&j);
		free(bigres);
	}
	src = store_size(st, &size1);
	CHECK(src == STORE_OK && size1 - size0 >= BIG / 2,
	      "%s: store_size grows by a 256 kB result (%lld -> %lld bytes)", be, size0, size1);

	/* the error path of a failing job */
	store_job k, g;
	store_job_submit(st, "modal.axial", "key-epath", "{}", NULL, 10, &k, &ex);
	store_job_claim(st, "ep", 30, &j);
	CHECK(strcmp(j.id, k.id) == 0 && j.error_path[0] == '\0', "%s: no error path before", be);
	rc = store_job_set_error_path(st, j.id, "model.sections[2].length");
	store_job_finish(st, j.id, "ep", JOB_FAILED, NULL, NULL, "bad_input", "too short");
	store_job_get(st, k.id, &g);
	CHECK(rc == STORE_OK && g.state == JOB_FAILED &&
		      strcmp(g.error_path, "model.sections[2].length") == 0,
	      "%s: set_error_path: the failed job names its field (%s)", be, g.error_path);
	store_job_clear(&g);
	store_job *list = NULL;
	int nl = 0;
	store_job_list(st, NULL, JOB_FAILED, NULL, 1, &list, &nl);
	CHECK(nl == 1 && strcmp(list[0].id, k.id) == 0 &&
		      strcmp(list[0].error_path, "model.sections[2].length") == 0,
	      "%s: the listing carries the error path", be);
	store_job_list_free(list, nl);
	store_job_set_error_path(st, k.id, "");
	store_job_get(st, k.id, &g);
	CHECK(g.error_path[0] == '\0', "%s: set_error_path \"\" stores none", be);
	store_job_clear(&g);
	store_job_clear(&j);
	store_job_clear(&k);
out:
	store_close(h1);
	store_close(h2);
}

/* ---- API keys ---------------------------------------------------------------------------- */
static int key_count;
static void count_key(void *ctx, const store_key *k, const char *label, long long created)
{
	(void)ctx;
	if (strcmp(k->id, "k0123456789ab") == 0 && label && strcmp(label, "ops") == 0 &&
	    k->rate_per_min == 7 && created > 0)
		key_count++;
}

static void test_keys(store *st)
{
	store_key k;
	int rc = store_key_create(st, "k0123456789ab", "hash-of-key-1", "submit", "ops", 7, 3);
	CHECK(rc == STORE_OK, "%s: key_create", be);
	CHECK(store_key_create(st, "k0123456789ab", "hash-of-key-1", "submit", "ops", 7, 3) != STORE_OK,
	      "%s: a duplicate key is refused", be);
	rc = store_key_lookup(st, "hash-of-key-1", &k);
	CHECK(rc == STORE_OK && strcmp(k.id, "k0123456789ab") == 0 && strcmp(k.role, "submit") == 0 &&
		      k.rate_per_min == 7 && k.max_active == 3 && k.revoked_ms == 0,
	      "%s: key_lookup by hash", be);
	CHECK(store_key_lookup(st, "nohash", &k) == STORE_ENOTFOUND, "%s: lookup of no key", be);
	key_count = 0;
	CHECK(store_key_list(st, count_key, NULL) == STORE_OK && key_count == 1, "%s: key_list", be);
	store_job j;
	int ex;
	long long n = -1;
	store_job_submit(st, "modal.axial", "key-by-key", "{}", NULL, 10, &j, &ex);
	store_job_set_submitter(st, j.id, "k0123456789ab");
	store_job_set_submitter(st, j.id, "kother");
	rc = store_count_active_by(st, "k0123456789ab", &n);
	CHECK(rc == STORE_OK && n == 1,
	      "%s: count_active_by the first submitter (%lld)", be, n);
	store_job_clear(&j);
	CHECK(store_key_revoke(st, "k0123456789ab") == STORE_OK, "%s: revoke", be);
	CHECK(store_key_revoke(st, "k0123456789ab") == STORE_ENOTFOUND, "%s: revoke twice", be);
	store_key_lookup(st, "hash-of-key-1", &k);
	CHECK(k.revoked_ms > 0, "%s: a revoked key says when", be);
	int wait = -1;
	rc = store_rate_take(st, "k0123456789ab", 2, &wait);
	if (store_is_shared(st)) {
		int w2 = -1, w3 = -1;
		store_rate_take(st, "k0123456789ab", 2, &w2);
		store_rate_take(st, "k0123456789ab", 2, &w3);
		/* 2 a minute, bucket full: two go, the third waits 30 s (one token's refill) */
		CHECK(rc == STORE_OK && wait == 0 && w2 == 0 && w3 >= 29 && w3 <= 30,
		      "%s: a key's rate is counted in the store (waits %d %d %d)", be, wait, w2, w3);
	} else {
		CHECK(rc == STORE_ENOTFOUND, "%s: the embedded store leaves rates to the process", be);
	}
}

/* ---- Uploads ---------------------------------------------------------------------------- */
static void test_uploads(store *st)
{
	char src[4200], dst[4200], path[4300], id[65];
	snprintf(src, sizeof src, "%s/up-src", dir);
	snprintf(dst, sizeof dst, "%s/up-dst", dir);
	mkdir(src, 0700);
	mkdir(dst, 0700);
	/* 2.5 chunks of pseudo-random bytes: several rows and a short last one */
	size_t size = (5u << 20) / 2 + 12345;
	unsigned char *buf = malloc(size);
	unsigned long long x = 88172645463325252ull;
	for (size_t i = 0; i < size; i++) {
		x ^= x << 13, x ^= x >> 7, x ^= x << 17;
		buf[i] = (unsigned char)x;
	}
	struct sha256_ctx c;
	uint8_t d[SHA256_DIGEST_SIZE];
	sha256_init(&c);
	sha256_update(&c, size, buf);
	sha256_digest(&c, sizeof d, d);
	for (int i = 0; i < SHA256_DIGEST_SIZE; i++)
		snprintf(id + 2 * i, 3, "%02x", d[i]);
	snprintf(path, sizeof path, "%s/%s", src, id);
	FILE *f = fopen(path, "wb");
	fwrite(buf, 1, size, f);
	fclose(f);
	CHECK(store_upload_put(st, id, path) == STORE_OK, "%s: upload_put", be);
	CHECK(store_upload_put(st, id, path) == STORE_OK, "%s: upload_put of a stored id", be);
	CHECK(store_upload_fetch(st, id, src) == STORE_OK, "%s: fetch where the file is", be);
	int rc = store_upload_fetch(st, id, dst);
	if (store_is_shared(st)) {
		snprintf(path, sizeof path, "%s/%s", dst, id);
		unsigned char *back = malloc(size + 1);
		f = fopen(path, "rb");
		size_t got = f ? fread(back, 1, size + 1, f) : 0;
		if (f)
			fclose(f);
		CHECK(rc == STORE_OK && got == size && memcmp(back, buf, size) == 0,
		      "%s: fetch into another folder gives the same %zu bytes (got %zu)", be, size, got);
		free(back);
		char msg[256];
		CHECK(store_integrity(st, msg, sizeof msg) == STORE_OK, "%s: integrity with uploads: %s",
		      be, msg);
	} else {
		CHECK(rc == STORE_ENOTFOUND, "%s: the embedded store has no uploads of other folders", be);
	}
	CHECK(store_upload_fetch(st, "00000000000000000000000000000000000000000000000000000000000000ff",
				 dst) == STORE_ENOTFOUND,
	      "%s: fetch of no upload: ENOTFOUND", be);
	free(buf);
}

/* ---- Two handles (two nodes) at once --------------------------------------------------- */
#define RACE_JOBS 60
typedef struct {
	store *st;
	char owner[16];
	int claimed;
	char ids[RACE_JOBS][40];
	int submit_existing, submit_rc;
	char submit_id[40];
	pthread_barrier_t *bar;
} node;

static void *claim_all(void *arg)
{
	node *n = arg;
	store_job j;
	pthread_barrier_wait(n->bar);
	while (store_job_claim(n->st, n->owner, 30, &j) == STORE_OK) {
		snprintf(n->ids[n->claimed++], 40, "%s", j.id);
		store_job_finish(n->st, j.id, n->owner, JOB_SUCCEEDED, "{}", NULL, NULL, NULL);
		store_job_clear(&j);
	}
	return NULL;
}

static void *submit_same(void *arg)
{
	node *n = arg;
	store_job j;
	pthread_barrier_wait(n->bar);
	n->submit_rc = store_job_submit(n->st, "modal.axial", "key-race", "{}", NULL, 1000, &j,
					&n->submit_existing);
	snprintf(n->submit_id, sizeof n->submit_id, "%s", j.id);
	store_job_clear(&j);
	return NULL;
}

static atomic_int events_ended;
static char event_id[40];
static void on_event(void *ctx, int event, const char *job_id)
{
	(void)ctx;
	if (event == STORE_EVENT_ENDED && strcmp(job_id, event_id) == 0)
		atomic_fetch_add(&events_ended, 1);
}

static void test_two_nodes(store *st)
{
	store *st2 = NULL;
	pthread_barrier_t bar;
	pthread_t t[2];
	node nodes[2];
	int ex;
	drain(st);
	if (open_store(&st2) != STORE_OK) {
		CHECK(0, "%s: a second handle opens", be);
		return;
	}
	memset(nodes, 0, sizeof nodes);
	pthread_barrier_init(&bar, NULL, 2);
	for (int i = 0; i < RACE_JOBS; i++) {
		char key[32];
		store_job j;
		snprintf(key, sizeof key, "key-race-%d", i);
		store_job_submit(st, "modal.axial", key, "{}", NULL, 1000, &j, &ex);
		store_job_clear(&j);
	}
	for (int i = 0; i < 2; i++) {
		nodes[i].st = i ? st2 : st;
		snprintf(nodes[i].owner, sizeof nodes[i].owner, "node-%d", i);
		nodes[i].bar = &bar;
		pthread_create(&t[i], NULL, claim_all, &nodes[i]);
	}
	for (int i = 0; i < 2; i++)
		pthread_join(t[i], NULL);
	int dup = 0;
	for (int a = 0; a < nodes[0].claimed; a++)
		for (int b = 0; b < nodes[1].claimed; b++)
			dup += strcmp(nodes[0].ids[a], nodes[1].ids[b]) == 0;
	CHECK(nodes[0].claimed + nodes[1].claimed == RACE_JOBS && dup == 0,
	      "%s: two nodes claiming at once take each of %d jobs once (%d + %d, %d twice)", be,
	      RACE_JOBS, nodes[0].claimed, nodes[1].claimed, dup);
	for (int i = 0; i < 2; i++)
		pthread_create(&t[i], NULL, submit_same, &nodes[i]);
	for (int i = 0; i < 2; i++)
		pthread_join(t[i], NULL);
	CHECK(nodes[0].submit_rc == STORE_OK && nodes[1].submit_rc == STORE_OK &&
		      nodes[0].submit_existing + nodes[1].submit_existing == 1 &&
		      strcmp(nodes[0].submit_id, nodes[1].submit_id) == 0,
	      "%s: the same request on two nodes at once makes one job", be);

	/* an ended job is announced to the other node's listener */
	atomic_store(&events_ended, 0);
	store_job j, k;
	store_job_submit(st, "modal.axial", "key-event", "{}", NULL, 1000, &k, &ex);
	snprintf(event_id, sizeof event_id, "%s", k.id);
	store_listen(st2, on_event, NULL);
	sleep_ms(300); /* the listener connects and LISTENs */
	store_job_claim(st, "node-0", 30, &j);
	while (strcmp(j.id, k.id) != 0 && j.id[0]) { /* the race job is also queued */
		store_job_finish(st, j.id, "node-0", JOB_SUCCEEDED, "{}", NULL, NULL, NULL);
		store_job_clear(&j);
		store_job_claim(st, "node-0", 30, &j);
	}
	store_job_finish(st, j.id, "node-0", JOB_SUCCEEDED, "{}", NULL, NULL, NULL);
	for (int i = 0; i < 100 && atomic_load(&events_ended) == 0; i++)
		sleep_ms(20);
	if (store_is_shared(st))
		CHECK(atomic_load(&events_ended) == 1, "%s: node B hears that node A finished a job",
		      be);
	else
		CHECK(atomic_load(&events_ended) == 0, "%s: the embedded store announces in-process only", be);
	store_listen(st2, NULL, NULL);
	store_job_clear(&j);
	store_job_clear(&k);
	pthread_barrier_destroy(&bar);
	store_close(st2);
}

/* ---- Tenancy: owners of jobs, batches, uploads; cancel by one owner; budgets ----------- */
static void test_owners(store *st)
{
	store_job a, b;
	store_job *jobs = NULL;
	int ex = -1, n = 0, prev = -1, cancelled = -1;
	double cost = -1;
	long long cases = -1;
	drain(st);
	int rc = store_job_submit_owned(st, "kA", 10.0, "modal.axial", "key-own-1", "{\"o\":1}", NULL,
					10, &a, &ex);
	CHECK(rc == STORE_OK && ex == 0, "%s: an owned submit makes a job", be);
	rc = store_job_submit_owned(st, "kB", 10.0, "modal.axial", "key-own-1", "{\"o\":1}", NULL, 10,
				    &b, &ex);
	CHECK(rc == STORE_OK && ex == 1 && strcmp(a.id, b.id) == 0,
	      "%s: the same request by another key is a cache hit on the same job", be);
	CHECK(store_owner_check(st, a.id, "kA") == STORE_OK &&
		      store_owner_check(st, a.id, "kB") == STORE_OK &&
		      store_owner_check(st, a.id, "kC") == STORE_ENOTFOUND,
	      "%s: both submitters own the shared job, a third key does not", be);
	rc = store_job_list_owned(st, "kA", NULL, -1, NULL, 100, &jobs, &n);
	int seen = 0;
	for (int i = 0; rc == STORE_OK && i < n; i++)
		seen += strcmp(jobs[i].id, a.id) == 0;
	store_job_list_free(jobs, n);
	CHECK(rc == STORE_OK && seen == 1, "%s: the owner's list shows the job", be);
	rc = store_job_list_owned(st, "kC", NULL, -1, NULL, 100, &jobs, &n);
	store_job_list_free(jobs, n);
	CHECK(rc == STORE_OK && n == 0, "%s: another key's list is empty (%d)", be, n);
	rc = store_job_list_owned(st, NULL, NULL, -1, NULL, 100, &jobs, &n);
	store_job_list_free(jobs, n);
	CHECK(rc == STORE_OK && n > 1, "%s: no owner (admin, auth off) lists every job", be);
	rc = store_key_usage(st, "kB", &cost, &cases);
	CHECK(rc == STORE_OK && cost == 10.0 && cases == 0,
	      "%s: the shared job's cost counts for each owner (%g s, %lld cases)", be, cost, cases);
	rc = store_job_cancel_owned(st, a.id, "kC", &prev, &cancelled);
	CHECK(rc == STORE_ENOTFOUND && cancelled == 0,
	      "%s: a key that does not own the job cannot cancel it (as if it did not exist)", be);
	rc = store_job_cancel_owned(st, a.id, "kA", &prev, &cancelled);
	store_job_clear(&b);
	store_job_get(st, a.id, &b);
	CHECK(rc == STORE_OK && cancelled == 0 && b.state == JOB_QUEUED &&
		      store_owner_check(st, a.id, "kA") == STORE_ENOTFOUND,
	      "%s: cancel by one of two owners withdraws that owner; the job waits on", be);
	store_job_clear(&b);
	rc = store_job_cancel_owned(st, a.id, "kB", &prev, &cancelled);
	store_job_get(st, a.id, &b);
	CHECK(rc == STORE_OK && cancelled == 1 && prev == JOB_QUEUED && b.state == JOB_CANCELLED,
	      "%s: cancel by the last owner cancels the job", be);
	store_key_usage(st, "kB", &cost, &cases);
	CHECK(cost == 0.0, "%s: a cancelled job costs its owners nothing (%g)", be, cost);
	store_job_clear(&a);
	store_job_clear(&b);

	/* batches: the owner owns the batch and each case; a shared case runs on */
	store_batch_case cs[2] = {
		{"modal.axial", "key-own-b1", "{\"b\":1}", NULL, NULL, 5.0},
		{"modal.axial", "key-own-b2", "{\"b\":2}", NULL, NULL, 5.0},
	};
	char bid[40];
	int n_new = 0, n_cached = 0;
	rc = store_batch_submit_owned(st, "kA", NULL, NULL, cs, 2, 100, bid, &n_new, &n_cached);
	CHECK(rc == STORE_OK && n_new == 2, "%s: an owned batch", be);
	rc = store_key_usage(st, "kA", &cost, &cases);
	CHECK(rc == STORE_OK && cost == 10.0 && cases == 2,
	      "%s: a batch's cases and costs count for its owner (%g s, %lld cases)", be, cost, cases);
	CHECK(store_owner_check(st, bid, "kA") == STORE_OK &&
		      store_owner_check(st, bid, "kB") == STORE_ENOTFOUND,
	      "%s: the batch is its owner's only", be);
	CHECK(store_batch_cancel_owned(st, bid, "kB", &cancelled) == STORE_ENOTFOUND,
	      "%s: another key cannot cancel the batch", be);
	{
		/* a second batch of kA's and one of kB's: the lists, newest first, by owner */
		store_batch_case c2 = {"modal.axial", "key-own-l1", "{\"l\":1}", NULL, NULL, 1.0};
		store_batch_case c3 = {"modal.axial", "key-own-l2", "{\"l\":2}", NULL, NULL, 1.0};
		char bid2[40], bid3[40];
		store_batch *v = NULL;
		int nv = 0, ok;
		store_batch_submit_owned(st, "kA", "second", NULL, &c2, 1, 100, bid2, &n_new, &n_cached);
		store_batch_submit_owned(st, "kB", NULL, NULL, &c3, 1, 100, bid3, &n_new, &n_cached);
		rc = store_batch_list(st, "kA", NULL, 10, &v, &nv);
		ok = rc == STORE_OK && nv == 2 && strcmp(v[0].id, bid2) == 0 && strcmp(v[1].id, bid) == 0 &&
		     v[0].n_cases == 1 && v[0].label && strcmp(v[0].label, "second") == 0 && v[1].n_cases == 2 &&
		     v[1].n_ended == 0;
		store_batch_list_free(v, nv);
		CHECK(ok, "%s: batch_list gives an owner's batches, newest first, with size and label (n %d)", be, nv);
		rc = store_batch_list(st, "kA", bid2, 10, &v, &nv);
		ok = rc == STORE_OK && nv == 1 && strcmp(v[0].id, bid) == 0;
		store_batch_list_free(v, nv);
		CHECK(ok, "%s: batch_list before a batch gives the older ones (n %d)", be, nv);
		rc = store_batch_list(st, NULL, NULL, 2, &v, &nv);
		ok = rc == STORE_OK && nv == 2 && strcmp(v[0].id, bid3) == 0 && strcmp(v[1].id, bid2) == 0;
		store_batch_list_free(v, nv);
		CHECK(ok, "%s: batch_list of every owner, at most limit (n %d)", be, nv);
	}
	rc = store_job_submit_owned(st, "kB", 5.0, "modal.axial", "key-own-b2", "{\"b\":2}", NULL, 10,
				    &b, &ex);
	CHECK(rc == STORE_OK && ex == 1, "%s: another key asks for one of the batch's cases", be);
	rc = store_batch_cancel_owned(st, bid, "kA", &cancelled);
	store_job_clear(&a);
	store_job_get(st, b.id, &a);
	CHECK(rc == STORE_OK && cancelled == 1 && a.state == JOB_QUEUED,
	      "%s: the batch's cancel spares the case another key waits on (%d cancelled)", be,
	      cancelled);
	store_job_clear(&a);
	store_job_clear(&b);

	/* uploads and per-key budgets */
	const char *up = "1111111111111111111111111111111111111111111111111111111111111111";
	CHECK(store_owner_add(st, up, "kA") == STORE_OK && store_owner_add(st, up, "kA") == STORE_OK &&
		      store_owner_check(st, up, "kA") == STORE_OK &&
		      store_owner_check(st, up, "kB") == STORE_ENOTFOUND,
	      "%s: an upload's owner (added twice: idempotent)", be);
	store_key k;
	store_key_create(st, "kbudget00001", "hash-of-budget-key", "submit", NULL, 0, 0);
	rc = store_key_set_budget(st, "kbudget00001", 3600, 500);
	store_key_lookup(st, "hash-of-budget-key", &k);
	CHECK(rc == STORE_OK && k.cost_budget == 3600 && k.batch_cases_max == 500,
	      "%s: a key's own budgets are stored", be);
	CHECK(store_key_set_budget(st, "knosuch", 1, 1) == STORE_ENOTFOUND,
	      "%s: budgets of no key", be);
}

/* ---- Retention: prune by age and by size, whole batches, never live work -------------- */
static long long now_ms(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_REALTIME, &ts);
	return (long long)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

/* Finishes every queued job (succeeded, with a result of body). */
static void finish_all(store *st, const char *body)
{
	store_job j;
	while (store_job_claim(st, "pruner-test", 30, &j) == STORE_OK) {
		store_job_finish(st, j.id, "pruner-test", JOB_SUCCEEDED, body, NULL, NULL, NULL);
		store_job_clear(&j);
	}
}

typedef struct {
	int jobs, batches, uploads;
	int named; /* how often the id in `watch` was reported */
	const char *watch;
} prune_seen;

static void on_pruned(void *ctx, const char *what, const char *id)
{
	prune_seen *p = ctx;
	if (strcmp(what, "job") == 0)
		p->jobs++;
	else if (strcmp(what, "batch") == 0)
		p->batches++;
	else if (strcmp(what, "upload") == 0)
		p->uploads++;
	if (p->watch && id && strcmp(id, p->watch) == 0)
		p->named++;
}

/* A result of n bytes of JSON (a string of x). */
static char *big_body(size_t n)
{
	char *b = malloc(n + 16);
	if (!b)
		return NULL;
	memcpy(b, "{\"x\":\"", 6);
	memset(b + 6, 'x', n);
	memcpy(b + 6 + n, "\"}", 3);
	return b;
}

static void test_prune(store *st)
{
	store_job a, q, j;
	int ex;
	char b1[40], b2[40];
	int n_new, n_cached;
	char *body = big_body(100000);
	drain(st);
	finish_all(st, "{}");
	/* everything older is removed first, so the counts below are this test's */
	store_prune_opts o = {.older_than_ms = now_ms() + 1000};
	store_prune_report r;
	CHECK(store_prune(st, &o, &r) == STORE_OK, "%s: prune of the earlier tests' jobs", be);
	store_job_submit(st, "modal.axial", "key-prune-a", "{\"p\":1}", NULL, 10, &a, &ex);
	store_batch_case c1[2] = {{"modal.axial", "key-prune-b1", "{\"p\":2}", NULL, NULL, 1},
				  {"modal.axial", "key-prune-b2", "{\"p\":3}", NULL, NULL, 1}};
	store_batch_submit(st, NULL, NULL, c1, 2, 100, b1, &n_new, &n_cached);
	finish_all(st, body);
	long long t_mid = now_ms();
	sleep_ms(5);
	/* a live batch: one case done, one queued; and a queued job naming an upload */
	store_batch_case c2[2] = {{"modal.axial", "key-prune-c1", "{\"p\":4}", NULL, NULL, 1},
				  {"modal.axial", "key-prune-c2", "{\"p\":5}", NULL, NULL, 1}};
	store_batch_submit(st, NULL, NULL, c2, 2, 100, b2, &n_new, &n_cached);
	store_job_claim(st, "pruner-test", 30, &j);
	store_job_finish(st, j.id, "pruner-test", JOB_SUCCEEDED, body, NULL, NULL, NULL);
	const char *kept_up = "2222222222222222222222222222222222222222222222222222222222222222";
	const char *gone_up = "3333333333333333333333333333333333333333333333333333333333333333";
	char canon[160];
	snprintf(canon, sizeof canon, "{\"params\":{\"upload\":\"%s\"}}", kept_up);
	store_job_submit(st, "identify.surface", "key-prune-q", canon, NULL, 10, &q, &ex);
	store_owner_add(st, kept_up, "kA");
	store_owner_add(st, gone_up, "kA");

	/* by age, before the window: nothing */
	prune_seen seen = {0};
	o = (store_prune_opts){.older_than_ms = t_mid - 60000, .each = on_pruned, .ctx = &seen};
	CHECK(store_prune(st, &o, &r) == STORE_OK && r.jobs == 0 && seen.jobs == 0,
	      "%s: nothing finished before the window: nothing goes", be);
	/* a dry run reports and keeps */
	o = (store_prune_opts){.older_than_ms = now_ms() + 1000, .uploads_before_ms = now_ms() + 1000,
			       .dry_run = 1, .each = on_pruned, .ctx = &seen};
	int rc = store_prune(st, &o, &r);
	store_job k;
	CHECK(rc == STORE_OK && r.jobs == 3 && r.batches == 1 && r.uploads >= 1 && seen.jobs == 3 &&
		      store_job_get(st, a.id, &k) == STORE_OK,
	      "%s: a dry run names 3 jobs, 1 batch, the unused uploads (%lld, %lld, %lld) and "
	      "removes none", be, r.jobs, r.batches, r.uploads);
	store_job_clear(&k);
	memset(&seen, 0, sizeof seen);
	seen.watch = kept_up;
	o.dry_run = 0;
	long long size_before = 0, size_after = 0;
	store_size(st, &size_before);
	rc = store_prune(st, &o, &r);
	store_size(st, &size_after);
	char *res = NULL;
	store_batch bb;
	store_batch_item *items = NULL;
	int ni = 0;
	CHECK(rc == STORE_OK && r.jobs == 3 && r.batches == 1 && seen.jobs == 3 &&
		      store_job_get(st, a.id, &k) == STORE_ENOTFOUND &&
		      store_result_get(st, a.id, &res) == STORE_ENOTFOUND &&
		      store_batch_get(st, b1, &bb, &items, &ni) == STORE_ENOTFOUND,
	      "%s: prune removes the old jobs, their results and their finished batch", be);
	CHECK(store_batch_get(st, b2, &bb, &items, &ni) == STORE_OK && ni == 2,
	      "%s: a live batch keeps all its jobs, the finished one too", be);
	store_batch_free(&bb, items, ni);
	CHECK(store_job_get(st, q.id, &k) == STORE_OK && k.state == JOB_QUEUED,
	      "%s: a queued job is never pruned", be);
	store_job_clear(&k);
	CHECK(r.uploads >= 1 && seen.named == 0 && store_owner_check(st, gone_up, "kA") ==
		      STORE_ENOTFOUND && store_owner_check(st, kept_up, "kA") == STORE_OK &&
		      store_upload_referenced(st, kept_up) == STORE_OK &&
		      store_upload_referenced(st, gone_up) == STORE_ENOTFOUND,
	      "%s: an old upload no job names goes, one a job names stays", be);
	CHECK(r.bytes_after < r.bytes_before - 250000,
	      "%s: the live bytes fall by the three results (%lld -> %lld)", be, r.bytes_before,
	      r.bytes_after);
	if (!store_is_shared(st))
		CHECK(size_after < size_before - 250000,
		      "%s: the database file gives the pages back (%lld -> %lld bytes)", be,
		      size_before, size_after);

	/* by size: the oldest finished jobs until under the cap */
	drain(st);
	o = (store_prune_opts){.older_than_ms = now_ms() + 1000};
	store_prune(st, &o, &r);
	char ids[16][40];
	for (int i = 0; i < 16; i++) {
		char key[32];
		snprintf(key, sizeof key, "key-prune-size-%d", i);
		store_job_submit(st, "modal.axial", key, "{}", NULL, 10, &k, &ex);
		snprintf(ids[i], sizeof ids[i], "%s", k.id);
		store_job_clear(&k);
		finish_all(st, body);
		sleep_ms(3);
	}
	/* 6 results' worth over: groups of 1, 2, 4 oldest take 7 jobs, the newest 9 stay */
	long long live = 0;
	store_live_bytes(st, &live);
	o = (store_prune_opts){.max_bytes = live - 550000};
	rc = store_prune(st, &o, &r);
	int first_gone = store_job_get(st, ids[0], &k) == STORE_ENOTFOUND;
	store_job_clear(&k);
	int last_kept = store_job_get(st, ids[15], &k) == STORE_OK;
	store_job_clear(&k);
	CHECK(rc == STORE_OK && r.bytes_after <= o.max_bytes && first_gone && last_kept &&
		      r.jobs >= 6 && r.jobs <= 12,
	      "%s: over retain_max_bytes the oldest finished jobs go until under (%lld jobs, %lld "
	      "<= %lld)", be, r.jobs, r.bytes_after, o.max_bytes);
	store_job_clear(&a);
	store_job_clear(&q);
	store_job_clear(&j);
	free(body);
}

int main(int argc, char **argv)
{
	store *st = NULL;
	if (argc != 3) {
		fprintf(stderr, "usage: test_store sqlite|postgresql://... DIR\n");
		return 2;
	}
	url = argv[1];
	dir = argv[2];
	snprintf(be, sizeof be, "%s", strncmp(url, "postgres", 8) == 0 ? "postgresql" : "sqlite");
	test_migrations();
	if (open_store(&st) != STORE_OK) {
		CHECK(0, "%s: the store opens", be);
		return 1;
	}
	test_submit(st);
	test_claim_finish(st);
	test_leases(st);
	test_batches(st);
	test_groups(st);
	test_keys(st);
	test_uploads(st);
	test_owners(st);
	test_prune(st);
	test_two_nodes(st);
	store_close(st);
	return check_done();
}
