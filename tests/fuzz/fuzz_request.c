/* tests/fuzz/fuzz_request.c: libFuzzer target for job-request validation (api_job_prepare:
 * JSON parsing, the kind table, units, models, canonical form and cache key) on fuzzed bodies.
 * A body that validates is only prepared and freed, never run (a valid request may be a long
 * job); its canonical form must itself validate to the same cache key (canonicalisation is a
 * fixed point: DESIGN 4, identical requests are one job). Every error must serialise.
 * Build and run: tests/fuzz/run.sh BUILD SECONDS. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "api.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	api_job_spec spec, again;
	api_error err;
	memset(&spec, 0, sizeof spec);
	memset(&err, 0, sizeof err);
	if (api_job_prepare((const char *)data, size, &spec, &err) != 0) {
		if (err.http_status < 400 || err.http_status > 599 || !err.code[0])
			abort(); /* every refusal is a 4xx/5xx with a machine code */
		char *e = api_error_json(&err);
		if (!e)
			abort();
		free(e);
		return 0;
	}
	memset(&again, 0, sizeof again);
	if (api_job_prepare(spec.canonical, strlen(spec.canonical), &again, &err) != 0 ||
	    strcmp(again.cache_key, spec.cache_key) != 0)
		abort();
	api_job_spec_free(&again);
	api_job_spec_free(&spec);
	return 0;
}
