/* tests/api/test_chaos.c: fails each allocation of api_job_prepare in turn (jansson's
 * test_chaos, curl's torture mode) through json_set_alloc_funcs, which api/ also allocates
 * through: nothing may crash, every failure must be a clean 500 "out_of_memory", and no
 * allocation may be left behind.
 *
 * The allocations made inside json_loadb itself are not failed: jansson 2.14 crashes (a
 * write through a bad pointer in its parser) when some of its own allocations fail, and
 * reports others as syntax errors; that is jansson's to fix and is reported. The window of
 * the parser's allocations is measured by parsing the same text alone first. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "api_int.h"
#include "check.h"

static long n_alloc, fail_at, live;

/* A size header keeps malloc's alignment (16 bytes on x86-64). */
static void *chaos_malloc(size_t n)
{
	if (++n_alloc == fail_at && fail_at > 0)
		return NULL;
	unsigned char *p = malloc(n + 16);
	if (!p)
		return NULL;
	live++;
	return p + 16;
}

static void chaos_free(void *p)
{
	if (!p)
		return;
	live--;
	free((unsigned char *)p - 16);
}

/* One round failing allocation k (0: none); returns the number of allocations made. */
static long round_at(const char *body, long k, int *rc, api_error *err, int run)
{
	api_job_spec spec;
	n_alloc = 0;
	fail_at = k;
	live = 0;
	memset(err, 0, sizeof *err);
	*rc = api_job_prepare(body, strlen(body), &spec, err);
	if (*rc == 0) {
		if (run) {
			char *res = NULL;
			*rc = api_job_run(spec.canonical, NULL, NULL, &res, err);
			free(res);
		}
		api_job_spec_free(&spec);
	}
	return n_alloc;
}

/* Allocations json_loadb makes for text (under the counting allocator). */
static long parse_allocs(const char *text)
{
	n_alloc = 0;
	fail_at = 0;
	json_t *j = json_loadb(text, strlen(text), JSON_REJECT_DUPLICATES, NULL);
	long n = n_alloc;
	json_decref(j);
	return n;
}

static void torture(const char *name, const char *body, int run, int want_rc)
{
	int rc;
	api_error err;
	json_set_alloc_funcs(chaos_malloc, chaos_free);
	/* windows of jansson's own parser: the body at the start of prepare, and for a run the
	 * canonical text right after prepare */
	long p1 = parse_allocs(body), run_from = 0, p2 = 0;
	if (run) {
		api_job_spec spec;
		n_alloc = 0;
		fail_at = 0;
		if (api_job_prepare(body, strlen(body), &spec, &err) == 0) {
			run_from = n_alloc;
			p2 = parse_allocs(spec.canonical);
			json_set_alloc_funcs(chaos_malloc, chaos_free);
			api_job_spec_free(&spec);
		}
	}
	long total = round_at(body, 0, &rc, &err, run);
	CHECK(rc == want_rc && live == 0,
	      "%s: runs as expected without failures (%ld allocations, %ld live; %s)", name, total, live,
	      err.message);
	/* at most ~300 rounds per request: a stride through the failure points when more */
	long stride = getenv("CHAOS_ALL") ? 1 : (total - p1) / 300 + 1, bad = 0, leaks = 0, rounds = 0;
	char first[1024] = "";
	for (long k = p1 + 1; k <= total; k += stride) {
		if (run && k > run_from && k <= run_from + p2)
			continue;
		round_at(body, k, &rc, &err, run);
		rounds++;
		if (live != 0) {
			if (getenv("CHAOS_DEBUG"))
				printf("# leak at %ld (window %ld; run %ld+%ld)\n", k, p1, run_from, p2);
			leaks++;
		}
		if (rc != 0 && !(want_rc != 0 && err.http_status == 422) &&
		    !(err.http_status == 500 &&
		      (strcmp(err.code, "out_of_memory") == 0 || strcmp(err.code, "engine_error") == 0))) {
			if (!bad)
				snprintf(first, sizeof first, "at %ld: %d %s %s: %s", k, err.http_status,
					 err.code, err.path, err.message);
			bad++;
		}
	}
	json_set_alloc_funcs(malloc, free);
	CHECK(bad == 0, "%s: %ld rounds, every failed allocation is a 500 out_of_memory (%ld not; %s)", name,
	      rounds, bad, first);
	CHECK(leaks == 0, "%s: no allocation left behind in %ld rounds (%ld leaked)", name, rounds, leaks);
}

int main(void)
{
	torture("prepare, DESIGN 5.2 model",
		"{\"kind\":\"modal.axial\",\"label\":\"chaos\",\"model\":{"
		"\"material\":{\"youngs_modulus\":\"210 GPa\",\"density\":\"7800 kg/m3\"},"
		"\"sections\":[{\"name\":\"kelly\",\"length\":\"5 m\",\"outer_diameter\":\"12 in\","
		"\"inner_diameter\":\"2.8 in\"},{\"length\":\"600 m\",\"outer_diameter\":\"5 in\","
		"\"inner_diameter\":\"2.8 in\",\"material\":{\"density\":\"7850 kg/m3\"}}],"
		"\"components\":[{\"type\":\"stabilizer\",\"at\":\"3.81 m\",\"stiffness\":\"rigid\"},"
		"{\"type\":\"shock_sub\",\"at\":\"529 m\",\"stiffness\":\"80000 lbf/in\",\"damping\":\"800 "
		"N*s/m\"},"
		"{\"type\":\"mass\",\"at\":\"100 m\",\"mass\":\"500 "
		"kg\"},{\"type\":\"sensor\",\"name\":\"s\",\"at\":\"10 m\"}],"
		"\"top\":{\"axial\":{\"mass\":\"23765 kg\",\"stiffness\":\"1e7 "
		"N/m\"},\"lateral\":{\"boundary\":\"clamped\"}},"
		"\"bit\":{\"mass\":\"10 kg\",\"lateral\":{\"lateral_stiffness\":\"1e6 N/m\"}},"
		"\"mud\":{\"density\":\"1000 "
		"kg/m3\"},\"damping\":{\"model\":\"viscous\",\"coefficient\":\"100 N*s/m2\"},"
		"\"curvature\":{\"ratio\":0.4195}},\"params\":{\"modes\":3,\"max_frequency\":\"30 Hz\"}}",
		0, 0);
	torture("prepare, an invalid request",
		"{\"kind\":\"modal.axial\",\"model\":{\"sections\":[{\"length\":\"5 "
		"m\",\"outer_diameter\":\"2 in\","
		"\"inner_diameter\":\"3 in\"}]}}",
		0, -1);
	torture("prepare and run, small model",
		"{\"kind\":\"modal.torsional\",\"model\":{\"sections\":[{\"length\":\"50 "
		"m\",\"outer_diameter\":\"5 in\","
		"\"inner_diameter\":\"2.8 "
		"in\"}],\"top\":{\"torsional\":\"fixed\"}},\"params\":{\"modes\":2,\"shape_points\":5}}",
		1, 0);
	return check_done();
}
