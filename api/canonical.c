/* api/canonical.c: the canonical form of a request (DESIGN 4): SI numbers rounded to 12
 * significant digits, defaults filled, keys sorted, compact; its SHA-256 is the cache key,
 * so "12 in" and "304.8 mm" are the same request. */
#include <math.h>
#include <nettle/sha2.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api_int.h"
#include "fmt.h"

double api_round_sig(double x)
{
	if (x == 0.0)
		return 0.0; /* also turns -0 into 0: one key for one value */
	/* 12 significant digits, correctly rounded; reading them back gives the double nearest
	 * that decimal, which prints the same again (api_fmt_round_sig: as the C library's
	 * "%.11e" and strtod, without them) */
	return api_fmt_round_sig(x, API_CANONICAL_DIGITS);
}

json_t *api_json_quantity(double si)
{
	if (isinf(si) && si > 0)
		return json_string("rigid");
	return json_real(api_round_sig(si));
}

static int dump_cb(const char *buffer, size_t size, void *data)
{
	return api_buf_append(data, buffer, size);
}

char *api_canonical_dump(const json_t *request)
{
	/* 17 digits print every double exactly, so reparsing the canonical text gives back
	 * the very numbers that were validated. api_json_write gives jansson's bytes
	 * (JSON_SORT_KEYS | JSON_COMPACT | JSON_REAL_PRECISION(17)) and reports every failed
	 * allocation. Where it declines, jansson dumps and its text is read back and compared
	 * with the tree: jansson 2.14's json_dumps can return a corrupted text (a key dropped)
	 * when one of its allocations fails (found by tests/api/test_chaos.c), and a wrong
	 * canonical text would be a wrong cache key. */
	const size_t flags = JSON_SORT_KEYS | JSON_COMPACT | JSON_REAL_PRECISION(17);
	api_buf b;
	char *out = NULL;
	json_t *back = NULL;
	api_buf_init(&b, API_MAX_BODY_BYTES * 4);
	api_json_status st = api_json_write(&b, request, 17, 1);
	if (st == API_JSON_UNSUPPORTED) {
		api_buf_free(&b);
		api_buf_init(&b, API_MAX_BODY_BYTES * 4);
		if (json_dump_callback(request, dump_cb, &b, flags) != 0 || b.failed || !b.s)
			goto out;
		back = json_loadb(b.s, b.len, JSON_REJECT_DUPLICATES, NULL);
		if (!back || !json_equal(back, (json_t *)request))
			goto out;
	} else if (st != API_JSON_OK || b.failed || !b.s) {
		goto out;
	}
	if ((out = api_malloc(b.len + 1)))
		memcpy(out, b.s, b.len + 1);
out:
	json_decref(back);
	api_buf_free(&b);
	return out;
}

void api_cache_key(const char *canonical, char hex[65])
{
	struct sha256_ctx ctx;
	uint8_t d[SHA256_DIGEST_SIZE];
	const char *v = api_version();
	static const char digits[] = "0123456789abcdef";
	sha256_init(&ctx);
	sha256_update(&ctx, strlen(canonical), (const uint8_t *)canonical);
	sha256_update(&ctx, 1, (const uint8_t *)"\n");
	sha256_update(&ctx, strlen(v), (const uint8_t *)v);
	sha256_digest(&ctx, SHA256_DIGEST_SIZE, d);
	for (int i = 0; i < SHA256_DIGEST_SIZE; i++) {
		hex[2 * i] = digits[d[i] >> 4];
		hex[2 * i + 1] = digits[d[i] & 15];
	}
	hex[64] = '\0';
}
