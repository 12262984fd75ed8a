/* api/fmt.c: the result and canonical texts without printf: correctly rounded "%.<P>g" of a
 * double by scaling in x87 extended precision (snprintf only for near ties), and a compact
 * JSON writer that reproduces jansson 2.14's json_dumps byte for byte. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmt.h"

/* jansson's own nesting limit for dumps (JSON_PARSER_MAX_DEPTH): deeper trees go to it */
#define FMT_MAX_DEPTH 2048
/* Powers of ten exact in long double (5^27 < 2^64): scaling by two of them is two roundings. */
#define FMT_POW_EXACT 27

static const long double pow10_exact[FMT_POW_EXACT + 1] = {
    1e0L,  1e1L,  1e2L,  1e3L,  1e4L,  1e5L,  1e6L,  1e7L,  1e8L,  1e9L,
    1e10L, 1e11L, 1e12L, 1e13L, 1e14L, 1e15L, 1e16L, 1e17L, 1e18L, 1e19L,
    1e20L, 1e21L, 1e22L, 1e23L, 1e24L, 1e25L, 1e26L, 1e27L,
};

/* x * 10^p with at most two roundings of 64-bit-mantissa arithmetic (relative error under
 * 2^-62); 0 when |p| is beyond the two-step range. */
static int scale10(double x, int p, long double *r)
{
	int q = p < 0 ? -p : p;
	long double v = x;
	if (q > 2 * FMT_POW_EXACT)
		return 0;
	if (q > FMT_POW_EXACT) {
		v = p < 0 ? v / pow10_exact[FMT_POW_EXACT] : v * pow10_exact[FMT_POW_EXACT];
		q -= FMT_POW_EXACT;
	}
	*r = p < 0 ? v / pow10_exact[q] : v * pow10_exact[q];
	return 1;
}

/* The P significant digits of x > 0 (finite, normal) correctly rounded, as an integer in
 * [10^(P-1), 10^P), and its decimal exponent: 1, or 0 when the fast path cannot decide. */
static int digits_fast(double x, int P, uint64_t *n, int *exp10)
{
	int k = (int)floor(log10(x));
	long double r = 0;
	for (int tries = 0; tries < 3; tries++) {
		if (!scale10(x, P - 1 - k, &r))
			return 0;
		if (r < pow10_exact[P - 1])
			k--;
		else if (r >= pow10_exact[P])
			k++;
		else
			break;
	}
	if (!(r >= pow10_exact[P - 1] && r < pow10_exact[P]))
		return 0;
	long double whole = floorl(r), frac = r - whole;
	/* |r - exact| < r * 2^-62 < 10^P * 2^-62; four times that is the undecidable band */
	long double band = pow10_exact[P] * 0x1p-60L;
	if (fabsl(frac - 0.5L) <= band)
		return 0;
	uint64_t d = (uint64_t)whole + (frac > 0.5L);
	if (d == (uint64_t)pow10_exact[P]) {
		d = (uint64_t)pow10_exact[P - 1];
		k++;
	}
	*n = d;
	*exp10 = k;
	return 1;
}

/* jansson's clean-up of a "%g" text in place: ".0" when it has no '.' or 'e', exponent
 * without '+' and leading zeros. Returns the new length. */
static size_t jansson_tidy(char *s, size_t len)
{
	char *e = memchr(s, 'e', len);
	if (!e && !memchr(s, '.', len) && !memchr(s, 'n', len) && !memchr(s, 'i', len)) {
		memcpy(s + len, ".0", 3);
		len += 2;
	}
	if (e) {
		char *start = e + 1, *end = start + 1;
		if (*start == '-')
			start++;
		while (*end == '0')
			end++;
		if (end != start) {
			memmove(start, end, len - (size_t)(end - s) + 1);
			len -= (size_t)(end - start);
		}
	}
	return len;
}

/* "%.<P>g" of the decimal d * 10^(k-P+1) (d with exactly P digits), tidied as jansson does. */
static size_t format_g(int neg, uint64_t d, int k, int P, char *out)
{
	char dig[20];
	size_t len = 0;
	for (int i = P - 1; i >= 0; i--) {
		dig[i] = (char)('0' + d % 10);
		d /= 10;
	}
	int nd = P; /* significant digits left after dropping trailing zeros */
	while (nd > 1 && dig[nd - 1] == '0')
		nd--;
	if (neg)
		out[len++] = '-';
	if (k < -4 || k >= P) {
		out[len++] = dig[0];
		if (nd > 1) {
			out[len++] = '.';
			memcpy(out + len, dig + 1, (size_t)nd - 1);
			len += (size_t)nd - 1;
		}
		out[len++] = 'e';
		int a = k;
		if (a < 0) {
			out[len++] = '-';
			a = -a;
		}
		char eb[4];
		int ne = 0;
		do {
			eb[ne++] = (char)('0' + a % 10);
			a /= 10;
		} while (a);
		while (ne)
			out[len++] = eb[--ne];
	} else if (k >= 0) {
		memcpy(out + len, dig, (size_t)k + 1);
		len += (size_t)k + 1;
		if (nd > k + 1) {
			out[len++] = '.';
			memcpy(out + len, dig + k + 1, (size_t)(nd - k - 1));
			len += (size_t)(nd - k - 1);
		} else {
			memcpy(out + len, ".0", 2); /* jansson's marker of a real */
			len += 2;
		}
	} else {
		out[len++] = '0';
		out[len++] = '.';
		for (int i = 0; i < -k - 1; i++)
			out[len++] = '0';
		memcpy(out + len, dig, (size_t)nd);
		len += (size_t)nd;
	}
	out[len] = '\0';
	return len;
}

size_t api_fmt_real(double x, int precision, char out[API_FMT_REAL_MAX])
{
	int P = precision <= 0 || precision > 17 ? 17 : precision;
	uint64_t d;
	int k;
	size_t len;
	if (x == 0.0) {
		len = signbit(x) ? 4 : 3;
		memcpy(out, signbit(x) ? "-0.0" : "0.0", len + 1);
	} else if (isnormal(x) && digits_fast(fabs(x), P, &d, &k)) {
		len = format_g(signbit(x) != 0, d, k, P, out);
	} else {
		int w = snprintf(out, API_FMT_REAL_MAX - 3, "%.*g", P, x);
		len = jansson_tidy(out, w > 0 ? (size_t)w : 0);
	}
	return len;
}

double api_fmt_round_sig(double x, int precision)
{
	char buf[API_FMT_REAL_MAX];
	int P = precision <= 0 || precision > 17 ? 17 : precision;
	uint64_t d;
	int k;
	double r;
	if (x == 0.0 || !isfinite(x)) {
		r = x;
	} else if (isnormal(x) && digits_fast(fabs(x), P, &d, &k) && d <= (1ull << 53) &&
		   k - (P - 1) >= -22 && k - (P - 1) <= 22) {
		int e = k - (P - 1);
		r = e < 0 ? (double)d / (double)pow10_exact[-e] : (double)d * (double)pow10_exact[e];
		if (signbit(x))
			r = -r;
	} else {
		snprintf(buf, sizeof buf, "%.*e", P - 1, x);
		r = strtod(buf, NULL);
	}
	return r;
}

/* ---- The JSON writer ------------------------------------------------------------------- */

/* Length of the valid UTF-8 sequence at s (jansson's rules: no overlong forms, no
 * surrogates, at most U+10FFFF), 0 when invalid. */
static size_t utf8_seq(const unsigned char *s, size_t left)
{
	unsigned c = s[0];
	size_t n = c < 0xC2 ? 0 : c < 0xE0 ? 2 : c < 0xF0 ? 3 : c < 0xF5 ? 4 : 0;
	if (!n || n > left)
		return 0;
	uint32_t cp = c & (0x7F >> n);
	for (size_t i = 1; i < n; i++) {
		if ((s[i] & 0xC0) != 0x80)
			return 0;
		cp = (cp << 6) | (s[i] & 0x3F);
	}
	if ((n == 3 && cp < 0x800) || (n == 4 && (cp < 0x10000 || cp > 0x10FFFF)) ||
	    (cp >= 0xD800 && cp <= 0xDFFF))
		return 0;
	return n;
}

static api_json_status put(api_buf *b, const char *s, size_t n)
{
	return api_buf_append(b, s, n) == 0 ? API_JSON_OK : API_JSON_FULL;
}

/* A string as jansson escapes it without JSON_ENSURE_ASCII / JSON_ESCAPE_SLASH. */
static api_json_status write_string(api_buf *b, const char *str, size_t len)
{
	static const char hex[] = "0123456789ABCDEF";
	const unsigned char *s = (const unsigned char *)str;
	size_t run = 0, i = 0;
	api_json_status st = put(b, "\"", 1);
	while (st == API_JSON_OK && i < len) {
		unsigned c = s[i];
		if (c >= 0x80) {
			size_t n = utf8_seq(s + i, len - i);
			if (!n)
				return API_JSON_UNSUPPORTED;
			i += n;
			continue;
		}
		if (c >= 0x20 && c != '"' && c != '\\') {
			i++;
			continue;
		}
		char esc[6] = {'\\', 0, 0, 0, 0, 0};
		size_t el = 2;
		switch (c) {
		case '"': esc[1] = '"'; break;
		case '\\': esc[1] = '\\'; break;
		case '\b': esc[1] = 'b'; break;
		case '\f': esc[1] = 'f'; break;
		case '\n': esc[1] = 'n'; break;
		case '\r': esc[1] = 'r'; break;
		case '\t': esc[1] = 't'; break;
		default:
			memcpy(esc + 1, "u00", 3);
			esc[4] = hex[c >> 4];
			esc[5] = hex[c & 15];
			el = 6;
		}
		st = put(b, str + run, i - run);
		if (st == API_JSON_OK)
			st = put(b, esc, el);
		run = ++i;
	}
	if (st == API_JSON_OK)
		st = put(b, str + run, len - run);
	if (st == API_JSON_OK)
		st = put(b, "\"", 1);
	return st;
}

typedef struct {
	const char *key;
	size_t len;
	json_t *value;
} fmt_member;

static int member_cmp(const void *a, const void *b)
{
	const fmt_member *x = a, *y = b;
	size_t n = x->len < y->len ? x->len : y->len;
	int r = memcmp(x->key, y->key, n);
	return r ? r : (x->len > y->len) - (x->len < y->len);
}

static api_json_status write_value(api_buf *b, const json_t *j, int P, int sort, int depth);

static api_json_status write_object(api_buf *b, const json_t *j, int P, int sort, int depth)
{
	size_t n = json_object_size(j), i = 0, klen;
	const char *key;
	json_t *v;
	fmt_member small[16], *m = small;
	api_json_status st = API_JSON_OK;
	if (n > sizeof small / sizeof small[0] && !(m = malloc(n * sizeof *m))) {
		b->failed = 1;
		return API_JSON_FULL;
	}
	json_object_keylen_foreach((json_t *)j, key, klen, v)
	{
		if (i < n)
			m[i++] = (fmt_member){key, klen, v};
	}
	if (sort)
		qsort(m, i, sizeof *m, member_cmp);
	st = put(b, "{", 1);
	for (size_t k = 0; st == API_JSON_OK && k < i; k++) {
		if (k)
			st = put(b, ",", 1);
		if (st == API_JSON_OK)
			st = write_string(b, m[k].key, m[k].len);
		if (st == API_JSON_OK)
			st = put(b, ":", 1);
		if (st == API_JSON_OK)
			st = write_value(b, m[k].value, P, sort, depth + 1);
	}
	if (st == API_JSON_OK)
		st = put(b, "}", 1);
	if (m != small)
		free(m);
	return st;
}

static api_json_status write_value(api_buf *b, const json_t *j, int P, int sort, int depth)
{
	char num[API_FMT_REAL_MAX];
	api_json_status st = API_JSON_OK;
	if (!j || depth > FMT_MAX_DEPTH)
		return API_JSON_UNSUPPORTED;
	switch (json_typeof(j)) {
	case JSON_NULL:
		return put(b, "null", 4);
	case JSON_TRUE:
		return put(b, "true", 4);
	case JSON_FALSE:
		return put(b, "false", 5);
	case JSON_INTEGER: {
		json_int_t v = json_integer_value(j);
		uint64_t u = v < 0 ? 0 - (uint64_t)v : (uint64_t)v;
		char t[24];
		int n = 0, l = 0;
		do {
			t[n++] = (char)('0' + u % 10);
			u /= 10;
		} while (u);
		if (v < 0)
			num[l++] = '-';
		while (n)
			num[l++] = t[--n];
		return put(b, num, (size_t)l);
	}
	case JSON_REAL:
		return put(b, num, api_fmt_real(json_real_value(j), P, num));
	case JSON_STRING:
		return write_string(b, json_string_value(j), json_string_length(j));
	case JSON_ARRAY:
		st = put(b, "[", 1);
		for (size_t i = 0, n = json_array_size(j); st == API_JSON_OK && i < n; i++) {
			if (i)
				st = put(b, ",", 1);
			if (st == API_JSON_OK)
				st = write_value(b, json_array_get(j, i), P, sort, depth + 1);
		}
		return st == API_JSON_OK ? put(b, "]", 1) : st;
	case JSON_OBJECT:
		return write_object(b, j, P, sort, depth);
	}
	return API_JSON_UNSUPPORTED;
}

api_json_status api_json_write(api_buf *b, const json_t *j, int precision, int sort_keys)
{
	return write_value(b, j, precision <= 0 || precision > 17 ? 17 : precision, sort_keys, 0);
}

static int dump_cb(const char *buffer, size_t size, void *data)
{
	return api_buf_append(data, buffer, size);
}

char *api_json_dump(const json_t *j, int precision, int sort_keys, size_t max)
{
	api_buf b;
	api_buf_init(&b, max);
	if (api_json_write(&b, j, precision, sort_keys) == API_JSON_UNSUPPORTED) {
		size_t flags = JSON_COMPACT | JSON_REAL_PRECISION(precision) | (sort_keys ? JSON_SORT_KEYS : 0);
		api_buf_free(&b);
		api_buf_init(&b, max);
		if (json_dump_callback(j, dump_cb, &b, flags) != 0)
			b.failed = 1;
	}
	return api_buf_steal(&b);
}
