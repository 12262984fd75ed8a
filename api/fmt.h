/* api/fmt.h: engine-free JSON output for api/: doubles printed exactly as jansson prints
 * them ("%.<P>g" plus its ".0"/exponent clean-up), and a compact JSON writer for whole trees. */
#ifndef API_FMT_H
#define API_FMT_H

#include <jansson.h>
#include <stddef.h>

#include "api_int.h"

/* Longest text api_fmt_real writes, with its NUL ("-" 17 digits "." "e-308" and slack). */
#define API_FMT_REAL_MAX 40

/* Writes x with `precision` significant digits (1..17; 0 means 17, as jansson) into out,
 * byte for byte what jansson 2.14 dumps for json_real(x) under JSON_REAL_PRECISION(precision):
 * C-locale "%.<P>g", ".0" appended when neither '.' nor 'e' is present, the exponent without
 * '+' and leading zeros. Correctly rounded (ties to even on the exact binary value) like the C
 * library: a fast extended-precision path, and snprintf where it cannot decide. Returns the
 * length written (no NUL counted). */
size_t api_fmt_real(double x, int precision, char out[API_FMT_REAL_MAX]);

/* x rounded to `precision` (1..17) significant digits: the double nearest the correctly
 * rounded decimal, exactly what strtod of snprintf("%.<P-1>e", x) gives (the decimal is
 * exact below 2^53 and scaled by one exact power of ten at most 10^22, one IEEE rounding:
 * Clinger's fast path; the C library otherwise). Zero, infinities and NaN come back as they
 * are. */
double api_fmt_round_sig(double x, int precision);

/* Statuses of api_json_write. */
typedef enum {
	API_JSON_OK = 0,
	API_JSON_FULL = -1,	   /* the buffer is full or out of memory (b->failed is set) */
	API_JSON_UNSUPPORTED = -2, /* a tree jansson must dump itself (invalid UTF-8, deep) */
} api_json_status;

/* Appends j to b as jansson's json_dumps(j, JSON_COMPACT | JSON_REAL_PRECISION(precision)
 * [| JSON_SORT_KEYS when sort_keys]) would, byte for byte. On API_JSON_UNSUPPORTED the
 * buffer holds a partial text: the caller resets it and uses jansson. */
api_json_status api_json_write(api_buf *b, const json_t *j, int precision, int sort_keys);

/* The text of j (api_json_write into a fresh buffer capped at max bytes, jansson's
 * json_dump_callback where the writer declines): a malloc'd string, or NULL when it
 * would exceed max bytes or memory ran out. */
char *api_json_dump(const json_t *j, int precision, int sort_keys, size_t max);

#endif
