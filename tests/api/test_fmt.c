/* tests/api/test_fmt.c: api/fmt.c against its reference, jansson 2.14's own json_dumps: the
 * same bytes for millions of random doubles (every binary exponent, engineering ranges, near
 * ties) at 12 and 17 digits, every precision on special values, round trip at 17 digits, and
 * random JSON trees (escapes, UTF-8, integers, sorted and unsorted keys). */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api_int.h"
#include "check.h"
#include "fmt.h"

static uint64_t rng = 0x9E3779B97F4A7C15u;

static uint64_t next(void)
{
	/* xorshift64*: a fixed seed, so a failure is repeatable */
	rng ^= rng >> 12;
	rng ^= rng << 25;
	rng ^= rng >> 27;
	return rng * 2685821657736338717u;
}

static double unit(void)
{
	return (double)(next() >> 11) * 0x1p-53;
}

/* What jansson dumps for json_real(x) at precision p: the reference. */
static int reference(double x, int p, char *out, size_t cap)
{
	json_t *r = json_real(x);
	char *s = r ? json_dumps(r, JSON_ENCODE_ANY | JSON_COMPACT | JSON_REAL_PRECISION(p)) : NULL;
	int ok = s && strlen(s) < cap;
	if (ok)
		memcpy(out, s, strlen(s) + 1);
	free(s);
	json_decref(r);
	return ok;
}

static long mismatches;

static void compare(double x, int p)
{
	char want[64], got[API_FMT_REAL_MAX];
	if (!isfinite(x))
		return; /* no JSON real: json_real refuses it, api/ writes null */
	size_t n = api_fmt_real(x, p, got);
	if (!reference(x, p, want, sizeof want) || strlen(got) != n || strcmp(want, got) != 0) {
		if (mismatches++ < 10)
			printf("# %a at %d digits: api_fmt_real \"%s\", jansson \"%s\"\n", x, p, got, want);
	}
}

/* A random double of one of four families: any bit pattern; engineering magnitudes; a
 * 12-digit decimal plus or minus an ulp or two (the near-tie band of 12 digits); a
 * half-integer scaled by a power of two (exact ties). */
static double sample(int family)
{
	double x;
	switch (family) {
	case 0: {
		uint64_t bits = next();
		memcpy(&x, &bits, sizeof x);
		break;
	}
	case 1:
		x = (unit() * 2 - 1) * pow(10, (int)(next() % 40) - 20);
		break;
	case 2: {
		double d = (double)(100000000000u + next() % 900000000000u) + 0.5;
		x = d * pow(10, (int)(next() % 30) - 15);
		for (int k = (int)(next() % 5) - 2; k != 0; k += k < 0 ? 1 : -1)
			x = nextafter(x, k < 0 ? 0 : INFINITY);
		break;
	}
	default:
		x = ldexp((double)(2 * (next() % 100000000000000u) + 1) / 2, (int)(next() % 40) - 20);
	}
	return x;
}

static void test_random(long n)
{
	long bad_trip = 0, bad_round = 0, finite = 0;
	mismatches = 0;
	for (long i = 0; i < n; i++) {
		double x = sample((int)(i % 4));
		if (!isfinite(x))
			continue;
		finite++;
		compare(x, 12);
		compare(x, 17);
		char s[API_FMT_REAL_MAX];
		api_fmt_real(x, 17, s);
		if (strtod(s, NULL) != x && bad_trip++ < 5)
			printf("# %a does not round-trip: \"%s\"\n", x, s);
		int p = 1 + (int)(i % 17);
		snprintf(s, sizeof s, "%.*e", p - 1, x);
		double want = strtod(s, NULL), got = api_fmt_round_sig(x, p);
		if (memcmp(&want, &got, sizeof got) != 0 && bad_round++ < 5)
			printf("# %a to %d digits: %a, strtod(\"%%.%de\") %a\n", x, p, got, p - 1, want);
	}
	CHECK(mismatches == 0, "%ld random finite doubles at 12 and 17 digits: %ld differ from jansson", finite,
	      mismatches);
	CHECK(bad_trip == 0, "17 digits read back to the same double (%ld failed)", bad_trip);
	CHECK(bad_round == 0, "api_fmt_round_sig equals strtod of \"%%.<P-1>e\" at 1..17 digits (%ld differ)",
	      bad_round);
}

static void test_special(void)
{
	static const double xs[] = {0.0, -0.0, 1.0, -1.0, 0.5, 2.5, 1e-5, 1e-4, 9.99999999999e-5, 0.0001,
				    123456789012.0, 1234567890123.0, 1e12, 1e17, 1e16, 1e22, 1e23, 1e-300,
				    DBL_MAX, -DBL_MAX, DBL_MIN, 4.9406564584124654e-324, DBL_EPSILON,
				    1000000000000.5, 999999999999.5, 0.1, 0.2, 0.3, 1.0 / 3, 2.0 / 3,
				    9.9999999999995, 99999999999.95, 9007199254740993.0, 210e9, 7800.0,
				    -0.07112, 3.14159265358979};
	mismatches = 0;
	for (size_t i = 0; i < sizeof xs / sizeof xs[0]; i++)
		for (int p = 1; p <= 17; p++)
			compare(xs[i], p);
	for (int e = -330; e <= 310; e++)
		for (int p = 1; p <= 17; p++) {
			compare(pow(10, e), p);
			compare(nextafter(pow(10, e), 0), p);
			compare(nextafter(pow(10, e), INFINITY), p);
			compare(ldexp(1, e * 3 > 1023 || e * 3 < -1074 ? e : e * 3), p);
		}
	CHECK(mismatches == 0, "special values, powers of ten and of two at every precision: %ld differ",
	      mismatches);
}

static json_t *random_tree(int depth);

static json_t *random_string(void)
{
	static const char *const pieces[] = {"a", "Z", "\"", "\\", "/", "\n", "\t", "\b", "\f", "\r", "\x01",
					     "\x1f", "\x7f", " ", "\xc3\xa9", "\xe2\x82\xac", "\xf0\x9f\x98\x80",
					     "kind", "length"};
	char s[128];
	size_t n = 0, parts = next() % 8;
	for (size_t i = 0; i < parts; i++) {
		const char *p = pieces[next() % (sizeof pieces / sizeof pieces[0])];
		memcpy(s + n, p, strlen(p));
		n += strlen(p);
	}
	if (next() % 16 == 0)
		s[n++] = '\0'; /* embedded NUL */
	return json_stringn(s, n);
}

static json_t *random_tree(int depth)
{
	int t = (int)(next() % (depth > 4 ? 5 : 7));
	json_t *j = NULL;
	switch (t) {
	case 0: j = next() % 3 == 0 ? json_null() : json_boolean(next() % 2); break;
	case 1: j = json_integer((json_int_t)next() >> (next() % 64)); break;
	case 2: j = json_real(next() % 2 ? sample((int)(next() % 4)) : (double)(int)(next() % 1000)); break;
	case 3:
	case 4: j = random_string(); break;
	case 5: {
		j = json_array();
		for (int i = (int)(next() % 6); i > 0; i--)
			json_array_append_new(j, random_tree(depth + 1));
		break;
	}
	default: {
		j = json_object();
		for (int i = (int)(next() % 6); i > 0; i--) {
			json_t *k = random_string();
			json_object_setn_new(j, json_string_value(k), json_string_length(k), random_tree(depth + 1));
			json_decref(k);
		}
	}
	}
	return j ? j : json_null();
}

static void test_trees(int n)
{
	int bad = 0;
	for (int i = 0; i < n; i++) {
		json_t *j = random_tree(0);
		if (!json_is_object(j) && !json_is_array(j)) {
			json_t *a = json_array();
			json_array_append_new(a, j);
			j = a;
		}
		for (int v = 0; v < 4; v++) {
			int p = v < 2 ? 12 : 17, sort = v % 2;
			size_t flags = JSON_COMPACT | JSON_REAL_PRECISION(p) | (sort ? JSON_SORT_KEYS : 0);
			char *want = json_dumps(j, flags), *got = api_json_dump(j, p, sort, 1u << 20);
			if (!want || !got || strcmp(want, got) != 0) {
				if (bad++ < 5)
					printf("# tree %d: jansson %s\n#   api_json_dump %s\n", i, want, got);
			}
			free(want);
			free(got);
		}
		json_decref(j);
	}
	CHECK(bad == 0, "%d random JSON trees, sorted and not, 12 and 17 digits: %d differ from jansson", n, bad);

	/* invalid UTF-8 (no check on the way in): jansson decides; it refuses, as do we */
	json_t *a = json_pack("[o]", json_stringn_nocheck("\xc3(", 2));
	char *s = api_json_dump(a, 12, 0, 1u << 20), *w = json_dumps(a, JSON_COMPACT);
	CHECK(!s && !w, "invalid UTF-8 is refused like jansson refuses it");
	free(s);
	free(w);
	json_decref(a);

	/* the cap: a text longer than max is NULL, never truncated */
	json_t *big = json_array();
	for (int i = 0; i < 1000; i++)
		json_array_append_new(big, json_real(1.0 / 3));
	s = api_json_dump(big, 17, 0, 1000);
	CHECK(!s, "a text over the cap is refused");
	free(s);
	json_decref(big);
}

int main(void)
{
	const char *env = getenv("FMT_TEST_SAMPLES");
	long n = env ? strtol(env, NULL, 10) : 1000000;
	test_special();
	test_random(n);
	test_trees(3000);
	printf("# %s\n", check_failures ? "FAILED" : "all passed");
	return check_failures != 0;
}
