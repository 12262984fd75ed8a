/* server/batch.c: batches (DESIGN 5.3, 5.6): a body of job requests or a CSV sweep over a
 * base request becomes validated cases committed in one transaction; a batch renders as
 * JSON (progress and every job's state) or as a CSV summary (one row per case).
 *
 * Decisions where DESIGN is silent:
 * - The body is JSON, one of {"jobs": [request...], "label"?} or
 *   {"base": request, "sweep_csv": "path,path\nvalue,value\n...", "label"?}.
 *   The sweep header names dotted request paths (params.rpm, model.sections[3].length);
 *   each row is one case: the base with those values set. A cell that reads whole as an
 *   integer or a finite number becomes a JSON number, true/false a boolean, anything else
 *   a string ("5 m", "120 rpm"); cells are trimmed, never quoted, so they hold no commas.
 *   Objects on a path are created when missing (params.new_field); array entries must
 *   exist. Lines that are empty or start with '#' are skipped.
 * - Every case is validated before anything is stored: one invalid case rejects the whole
 *   batch with 422 and a path into the body (jobs[4].model.sections[0].length, or
 *   sweep_csv with the row and column named in the message).
 * - Batch status: queued (nothing started), running, succeeded (every case), failed
 *   (all ended, some failed), cancelled (all ended, none failed, some cancelled).
 * - The CSV summary's headline columns are declared by each kind's row of api/kinds.c
 *   (api_kind_headlines); srv_headline computes them from a result. */
#include "srv.h"

#include <ctype.h>
#include <errno.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- Request paths: "model.sections[3].length" ------------------------------------------ */

typedef struct {
	char key[64]; /* "" for an index */
	long index;
} path_seg;

/* Splits a dotted path into at most cap segments; -1 when malformed. */
static int path_parse(const char *p, path_seg *seg, int cap)
{
	int n = 0;
	if (!*p)
		return -1;
	while (*p) {
		if (n >= cap)
			return -1;
		path_seg *s = &seg[n];
		s->key[0] = '\0';
		s->index = -1;
		if (*p == '[') {
			char *end = NULL;
			if (!isdigit((unsigned char)p[1]))
				return -1;
			errno = 0;
			long v = strtol(p + 1, &end, 10);
			if (errno || *end != ']' || v < 0 || v > 1000000)
				return -1;
			s->index = v;
			p = end + 1;
		} else {
			size_t k = strcspn(p, ".[");
			if (k == 0 || k >= sizeof s->key)
				return -1;
			for (size_t i = 0; i < k; i++)
				if (!(isalnum((unsigned char)p[i]) || p[i] == '_'))
					return -1;
			memcpy(s->key, p, k);
			s->key[k] = '\0';
			p += k;
		}
		n++;
		if (*p == '.') {
			p++;
			if (!*p || *p == '.' || *p == '[')
				return -1;
		} else if (*p && *p != '[') {
			return -1;
		}
	}
	return n;
}

/* Borrowed value at a parsed path, or NULL. */
static json_t *path_get(json_t *v, const path_seg *seg, int n)
{
	for (int i = 0; v && i < n; i++)
		v = seg[i].key[0] ? json_object_get(v, seg[i].key) : json_array_get(v, (size_t)seg[i].index);
	return v;
}

/* Sets value (stolen) at the path inside root; objects are created on the way, array
 * entries must exist. 0, or -1 with a sentence in why. */
static int path_set(json_t *root, const path_seg *seg, int n, json_t *value, char *why, size_t cap)
{
	json_t *v = root;
	for (int i = 0; i < n; i++) {
		int last = i == n - 1;
		if (seg[i].key[0]) {
			if (!json_is_object(v)) {
				snprintf(why, cap, "\"%.63s\" is not inside an object", seg[i].key);
				goto fail;
			}
			if (last)
				return json_object_set_new(v, seg[i].key, value) == 0 ? 0 : -1;
			json_t *next = json_object_get(v, seg[i].key);
			if (!next) {
				if (seg[i + 1].key[0] == '\0') {
					snprintf(why, cap, "\"%.63s\" does not exist to be indexed",
						 seg[i].key);
					goto fail;
				}
				next = json_object();
				if (!next || json_object_set_new(v, seg[i].key, next) != 0)
					goto fail;
			}
			v = next;
		} else {
			if (!json_is_array(v) || (size_t)seg[i].index >= json_array_size(v)) {
				snprintf(why, cap, "index [%ld] is past the end of the base request's array",
					 seg[i].index);
				goto fail;
			}
			if (last)
				return json_array_set_new(v, (size_t)seg[i].index, value) == 0 ? 0 : -1;
			v = json_array_get(v, (size_t)seg[i].index);
		}
	}
fail:
	json_decref(value);
	return -1;
}

/* ---- Headlines: the few numbers per case of the CSV summary -------------------------- */

/* The columns of each kind are declared by the kind's row in api/kinds.c
 * (api_kind_headlines); a summary has them in the kind table's order, each column once. */
/* Headline columns of one summary: every kind's at most (kinds x a few). */
#define SRV_MAX_HEADLINE_COLUMNS 64

/* Path segments in a headline or sweep path. */
#define BATCH_MAX_SEGS 16

static json_t *headline_at(json_t *res, const char *path)
{
	path_seg seg[BATCH_MAX_SEGS];
	int n = path_parse(path, seg, BATCH_MAX_SEGS);
	return n > 0 ? path_get(res, seg, n) : NULL;
}

/* Depth of nesting the headline scanner follows (results nest a few levels); deeper texts
 * are parsed whole. */
#define BATCH_SCAN_DEPTH 64

typedef enum { SCAN_FOUND, SCAN_ABSENT, SCAN_PARSE } scan_status;

static const char *scan_ws(const char *p, const char *e)
{
	while (p < e && (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r'))
		p++;
	return p;
}

/* The end of the string token at p (a '"'), NULL when unterminated; *plain: no escapes. */
static const char *scan_string(const char *p, const char *e, int *plain)
{
	*plain = 1;
	for (p++; p < e;) {
		const char *q = memchr(p, '"', (size_t)(e - p));
		if (!q)
			return NULL;
		/* the quote ends the string unless an odd run of backslashes escapes it */
		const char *b = q;
		while (b > p && b[-1] == '\\')
			b--;
		if (b < q || (q > p && memchr(p, '\\', (size_t)(q - p))))
			*plain = 0;
		if ((q - b) % 2 == 0)
			return q + 1;
		p = q + 1;
	}
	return NULL;
}

/* The end of the JSON value at p, NULL when the text cannot be followed. */
static const char *scan_value(const char *p, const char *e, int depth)
{
	int plain;
	if (p >= e)
		return NULL;
	if (*p == '"')
		return scan_string(p, e, &plain);
	if (*p == '{' || *p == '[') {
		char close = *p == '{' ? '}' : ']';
		if (depth >= BATCH_SCAN_DEPTH)
			return NULL;
		p = scan_ws(p + 1, e);
		if (p < e && *p == close)
			return p + 1;
		for (;;) {
			if (close == '}') {
				if (p >= e || *p != '"' || !(p = scan_string(p, e, &plain)))
					return NULL;
				p = scan_ws(p, e);
				if (p >= e || *p != ':')
					return NULL;
				p = scan_ws(p + 1, e);
			}
			if (!(p = scan_value(p, e, depth + 1)))
				return NULL;
			p = scan_ws(p, e);
			if (p < e && *p == ',')
				p = scan_ws(p + 1, e);
			else if (p < e && *p == close)
				return p + 1;
			else
				return NULL;
		}
	}
	/* a number or literal runs to the next structural character or white space */
	static const unsigned char stop[256] = {[','] = 1, [']'] = 1, ['}'] = 1, [' '] = 1, ['\t'] = 1,
						['\n'] = 1, ['\r'] = 1, ['"'] = 1, ['{'] = 1, ['['] = 1};
	const char *s = p;
	while (p < e && !stop[(unsigned char)*p])
		p++;
	return p > s ? p : NULL;
}

/* The span [*v, *vend) of the value at the path in the text [p, e), as json_object_get and
 * json_array_get would find it in the parsed tree (a repeated key: the last one). SCAN_PARSE
 * when the text is beyond the scanner (escaped keys, deep, malformed). */
static scan_status scan_path(const char *p, const char *e, const path_seg *seg, int n, const char **v,
			     const char **vend)
{
	int plain;
	p = scan_ws(p, e);
	for (int i = 0; i < n; i++) {
		const char *found = NULL;
		if (p >= e)
			return SCAN_PARSE;
		if (seg[i].key[0] ? *p != '{' : *p != '[')
			return scan_value(p, e, 0) ? SCAN_ABSENT : SCAN_PARSE;
		char close = *p == '{' ? '}' : ']';
		size_t klen = strlen(seg[i].key);
		long idx = 0;
		p = scan_ws(p + 1, e);
		if (p < e && *p == close)
			return SCAN_ABSENT;
		for (;;) {
			if (close == '}') {
				const char *k = p;
				if (p >= e || *p != '"' || !(p = scan_string(p, e, &plain)) || !plain)
					return SCAN_PARSE;
				int match = (size_t)(p - k - 2) == klen && memcmp(k + 1, seg[i].key, klen) == 0;
				p = scan_ws(p, e);
				if (p >= e || *p != ':')
					return SCAN_PARSE;
				p = scan_ws(p + 1, e);
				if (match)
					found = p;
			} else if (idx++ == seg[i].index) {
				found = p;
				break; /* an array has one entry per index */
			}
			if (!(p = scan_value(p, e, 1)))
				return SCAN_PARSE;
			p = scan_ws(p, e);
			if (p < e && *p == ',')
				p = scan_ws(p + 1, e);
			else if (p < e && *p == close)
				break;
			else
				return SCAN_PARSE;
		}
		if (!found)
			return SCAN_ABSENT;
		p = found;
	}
	if (!(*vend = scan_value(p, e, 0)))
		return SCAN_PARSE;
	*v = p;
	return SCAN_FOUND;
}

/* The value at path in the result text: parsed alone (what the whole parse would hold
 * there), or for API_HEADLINE_LEN an integer of its entries. *parse set when the text needs
 * the whole parse. */
static json_t *headline_scan(const char *text, const char *path, int count_only, int *parse)
{
	path_seg seg[BATCH_MAX_SEGS];
	const char *v = NULL, *vend = NULL;
	int n = path_parse(path, seg, BATCH_MAX_SEGS);
	if (n <= 0)
		return NULL;
	scan_status st = scan_path(text, text + strlen(text), seg, n, &v, &vend);
	if (st == SCAN_PARSE)
		*parse = 1;
	if (st != SCAN_FOUND)
		return NULL;
	if (count_only) {
		const char *p = scan_ws(v + 1, vend);
		json_int_t count = 0;
		if (*v != '[')
			return NULL;
		while (p < vend && *p != ']') {
			count++;
			p = scan_ws(scan_value(p, vend, 1), vend);
			if (p < vend && *p == ',')
				p = scan_ws(p + 1, vend);
		}
		return json_integer(count);
	}
	json_t *value = json_loadb(v, (size_t)(vend - v), JSON_DECODE_ANY, NULL);
	if (!value)
		*parse = 1; /* not a value jansson takes (an integer out of range): it decides */
	return value;
}

/* The headline from the whole parsed result (texts the scanner cannot follow). */
static json_t *headline_parsed(json_t *res, const api_headline *hl)
{
	json_t *h = json_object();
	for (int i = 0; h && hl && hl[i].column; i++) {
		json_t *v = headline_at(res, hl[i].path), *nv = NULL;
		if (hl[i].op == API_HEADLINE_VALUE && v) {
			nv = json_copy(v);
		} else if (hl[i].op == API_HEADLINE_LEN && json_is_array(v)) {
			nv = json_integer((json_int_t)json_array_size(v));
		} else if ((hl[i].op == API_HEADLINE_MAXABS || hl[i].op == API_HEADLINE_ARGMAX) &&
			   json_is_array(v)) {
			json_t *y = hl[i].op == API_HEADLINE_ARGMAX ? headline_at(res, hl[i].path2) : v;
			size_t best = 0, ny = json_array_size(y);
			double bv = -1;
			for (size_t k = 0; k < ny; k++) {
				double a = fabs(json_number_value(json_array_get(y, k)));
				if (a > bv) {
					bv = a;
					best = k;
				}
			}
			if (ny > 0)
				nv = hl[i].op == API_HEADLINE_MAXABS ? json_real(bv)
								     : json_copy(json_array_get(v, best));
		}
		if (nv)
			json_object_set_new(h, hl[i].column, nv);
	}
	return h;
}

/* The headline of the value-and-length columns (all but the array peaks) by scanning the
 * text: the result of a modal job is tens of kB of mode shapes around a few numbers, and
 * parsing all of it cost the job process as much as the job. NULL with *parse set when the
 * columns need the whole parse. */
static json_t *headline_scanned(const char *text, const api_headline *hl, int *parse)
{
	json_t *h = json_object();
	for (int i = 0; h && hl && hl[i].column && !*parse; i++) {
		json_t *nv = NULL;
		if (hl[i].op == API_HEADLINE_VALUE || hl[i].op == API_HEADLINE_LEN)
			nv = headline_scan(text, hl[i].path, hl[i].op == API_HEADLINE_LEN, parse);
		else
			*parse = 1;
		if (nv)
			json_object_set_new(h, hl[i].column, nv);
	}
	if (*parse) {
		json_decref(h);
		h = NULL;
	}
	return h;
}

char *srv_headline(const char *kind, const char *result_json)
{
	json_error_t je;
	json_t *res = NULL, *h = NULL;
	const api_headline *hl = api_kind_headlines(kind);
	char *out = NULL;
	int parse = 0;
	/* the text is api/'s own output (valid JSON, plain keys); anything the scanner cannot
	 * follow, and the array peaks, take the whole parse */
	if (result_json && (h = headline_scanned(result_json, hl, &parse)) == NULL && parse &&
	    (res = json_loads(result_json, 0, &je)))
		h = headline_parsed(res, hl);
	if (h)
		out = json_dumps(h, JSON_COMPACT | JSON_REAL_PRECISION(12));
	json_decref(h);
	json_decref(res);
	return out;
}

/* ---- Submitting ------------------------------------------------------------------------- */


/* A sweep cell as JSON: integer, number, boolean or string. NULL when empty. */
static json_t *batch_cell(const char *s)
{
	char *end = NULL;
	if (!*s)
		return NULL;
	errno = 0;
	long long iv = strtoll(s, &end, 10);
	if (!errno && end != s && *end == '\0')
		return json_integer((json_int_t)iv);
	errno = 0;
	double v = strtod(s, &end);
	if (end != s && *end == '\0')
		return isfinite(v) && !errno ? json_real(v) : json_string(s); /* api rejects */
	if (strcmp(s, "true") == 0)
		return json_true();
	if (strcmp(s, "false") == 0)
		return json_false();
	return json_stringn(s, strlen(s));
}

/* Trims s in place (ASCII space, tab, CR). */
static char *batch_trim(char *s)
{
	while (*s == ' ' || *s == '\t' || *s == '\r')
		s++;
	size_t n = strlen(s);
	while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t' || s[n - 1] == '\r'))
		s[--n] = '\0';
	return s;
}

/* Splits line (modified) at commas into at most cap cells; returns the count or cap + 1. */
static int batch_split(char *line, char **cells, int cap)
{
	int n = 0;
	char *p = line;
	for (;;) {
		char *comma = strchr(p, ',');
		if (comma)
			*comma = '\0';
		if (n >= cap)
			return cap + 1;
		cells[n++] = batch_trim(p);
		if (!comma)
			return n;
		p = comma + 1;
	}
}

typedef struct {
	json_t **reqs; /* the cases' requests */
	char **inputs; /* JSON arrays of the sweep cells, or NULL */
	int n, cap;
	json_t *columns; /* the sweep header, or NULL */
} batch_cases;

static void batch_cases_free(batch_cases *bc)
{
	for (int i = 0; i < bc->n; i++) {
		json_decref(bc->reqs[i]);
		if (bc->inputs)
			free(bc->inputs[i]);
	}
	free(bc->reqs);
	free(bc->inputs);
	json_decref(bc->columns);
	memset(bc, 0, sizeof *bc);
}

static int batch_add(batch_cases *bc, json_t *req, char *inputs, api_error *err)
{
	if (bc->n >= SRV_MAX_BATCH_CASES) {
		json_decref(req);
		free(inputs);
		srv_error(err, "limit_exceeded", bc->columns ? "sweep_csv" : "jobs",
			  "a batch holds at most %d cases", SRV_MAX_BATCH_CASES);
		return -1;
	}
	if (bc->n == bc->cap) {
		int nc = bc->cap ? 2 * bc->cap : 64;
		json_t **r = realloc(bc->reqs, (size_t)nc * sizeof *r);
		if (r)
			bc->reqs = r;
		char **in = realloc(bc->inputs, (size_t)nc * sizeof *in);
		if (in)
			bc->inputs = in;
		if (!r || !in) {
			json_decref(req);
			free(inputs);
			srv_error(err, "out_of_memory", NULL, "out of memory");
			return -1;
		}
		bc->cap = nc;
	}
	bc->reqs[bc->n] = req;
	bc->inputs[bc->n] = inputs;
	bc->n++;
	return 0;
}

/* Expands the sweep CSV over base into cases. */
static int batch_sweep(json_t *base, const char *csv_in, size_t csv_len, batch_cases *bc, api_error *err)
{
	int result = -1;
	char *csv = malloc(csv_len + 1);
	char *cells[SRV_MAX_SWEEP_COLUMNS + 1];
	path_seg segs[SRV_MAX_SWEEP_COLUMNS][BATCH_MAX_SEGS];
	int nsegs[SRV_MAX_SWEEP_COLUMNS];
	int ncol = 0, row = 0;
	char why[200];

	if (!csv) {
		srv_error(err, "out_of_memory", NULL, "out of memory");
		return -1;
	}
	memcpy(csv, csv_in, csv_len);
	csv[csv_len] = '\0';
	if (strlen(csv) != csv_len) {
		srv_error(err, "invalid_value", "sweep_csv", "sweep_csv contains a NUL character");
		goto out;
	}
	int lineno = 0;
	for (char *line = csv, *next = NULL; line; line = next) {
		char *nl = strchr(line, '\n');
		next = nl ? nl + 1 : NULL;
		if (nl)
			*nl = '\0';
		lineno++;
		char *t = batch_trim(line);
		if (*t == '\0' || *t == '#')
			continue;
		int n = batch_split(t, cells, SRV_MAX_SWEEP_COLUMNS);
		if (ncol == 0) {
			if (n > SRV_MAX_SWEEP_COLUMNS) {
				srv_error(err, "limit_exceeded", "sweep_csv",
					  "the sweep has more than %d columns", SRV_MAX_SWEEP_COLUMNS);
				goto out;
			}
			bc->columns = json_array();
			for (int c = 0; c < n; c++) {
				nsegs[c] = path_parse(cells[c], segs[c], BATCH_MAX_SEGS);
				if (nsegs[c] <= 0 || (strcmp(segs[c][0].key, "model") != 0 &&
						      strcmp(segs[c][0].key, "params") != 0 &&
						      strcmp(segs[c][0].key, "label") != 0)) {
					srv_error(err, "invalid_value", "sweep_csv",
						  "sweep_csv header column %d (\"%.80s\") must be a "
						  "dotted path into model or params, such as "
						  "params.rpm or model.sections[3].length",
						  c + 1, cells[c]);
					goto out;
				}
				json_array_append_new(bc->columns, json_string(cells[c]));
			}
			ncol = n;
			continue;
		}
		row++;
		if (n != ncol) {
			srv_error(err, "invalid_value", "sweep_csv",
				  "sweep_csv line %d has %d cells; the header has %d", lineno,
				  n > SRV_MAX_SWEEP_COLUMNS ? n - 1 : n, ncol);
			goto out;
		}
		json_t *req = json_deep_copy(base);
		json_t *in = json_array();
		if (!req || !in) {
			json_decref(req);
			json_decref(in);
			srv_error(err, "out_of_memory", NULL, "out of memory");
			goto out;
		}
		for (int c = 0; c < ncol; c++) {
			json_t *v = batch_cell(cells[c]);
			if (!v) {
				srv_error(err, "invalid_value", "sweep_csv",
					  "sweep_csv line %d, column %d is empty", lineno, c + 1);
				json_decref(req);
				json_decref(in);
				goto out;
			}
			json_array_append_new(in, json_string(cells[c]));
			if (path_set(req, segs[c], nsegs[c], v, why, sizeof why) != 0) {
				srv_error(err, "invalid_value", "sweep_csv", "sweep_csv column %d (%s): %s",
					  c + 1, json_string_value(json_array_get(bc->columns, (size_t)c)),
					  why);
				json_decref(req);
				json_decref(in);
				goto out;
			}
		}
		char *ins = json_dumps(in, JSON_COMPACT);
		json_decref(in);
		if (batch_add(bc, req, ins, err) != 0)
			goto out;
	}
	if (ncol == 0 || row == 0) {
		srv_error(err, "invalid_value", "sweep_csv",
			  "sweep_csv needs a header line of request paths and at least one row");
		goto out;
	}
	result = 0;
out:
	free(csv);
	return result;
}

/* Prefixes err->path with where the case sits in the batch body. */
static void batch_case_error(api_error *err, const batch_cases *bc, int i)
{
	char buf[sizeof err->message + sizeof err->path + 64];
	if (bc->columns) {
		if (err->path[0])
			snprintf(buf, sizeof buf, "sweep_csv row %d: %s (%s)", i + 1, err->message,
				 err->path);
		else
			snprintf(buf, sizeof buf, "sweep_csv row %d: %s", i + 1, err->message);
		memcpy(err->message, buf, sizeof err->message - 1);
		err->message[sizeof err->message - 1] = '\0';
		snprintf(err->path, sizeof err->path, "sweep_csv");
		return;
	}
	snprintf(buf, sizeof buf, "jobs[%d]%s%s", i, err->path[0] ? "." : "", err->path);
	memcpy(err->path, buf, sizeof err->path - 1);
	err->path[sizeof err->path - 1] = '\0';
}

/* Reads a batch body into bc (its cases, as requests with their sweep inputs): *root keeps
 * the parsed body (caller frees), *label is borrowed from it. 0, or -1 with *err. */
static int batch_read(const char *body, size_t len, json_t **root, const char **label,
		      batch_cases *bc, api_error *err)
{
	int result = -1;
	json_error_t je;

	if (api_json_depth(body, len) > SRV_MAX_BATCH_DEPTH) {
		srv_error(err, "limit_exceeded", NULL, "the batch nests deeper than %d levels",
			  SRV_MAX_BATCH_DEPTH);
		goto out;
	}
	*root = json_loadb(body, len, JSON_REJECT_DUPLICATES, &je);
	if (!*root) {
		srv_error(err, "invalid_json", NULL, "the batch is not valid JSON: %s (line %d, column %d)",
			  je.text, je.line, je.column);
		goto out;
	}
	if (!json_is_object(*root)) {
		srv_error(err, "invalid_value", NULL,
			  "a batch is a JSON object with \"jobs\", or "
			  "\"base\" and \"sweep_csv\"");
		goto out;
	}
	const char *key;
	json_t *v;
	json_object_foreach(*root, key, v)
	{
		if (strcmp(key, "jobs") != 0 && strcmp(key, "base") != 0 && strcmp(key, "sweep_csv") != 0 &&
		    strcmp(key, "label") != 0) {
			srv_error(err, "unknown_field", key,
				  "unknown field \"%.64s\" in the batch "
				  "(expected jobs, or base and sweep_csv, and label)",
				  key);
			goto out;
		}
	}
	json_t *jl = json_object_get(*root, "label");
	if (jl) {
		if (!json_is_string(jl) || json_string_length(jl) > SRV_MAX_LABEL_CHARS) {
			srv_error(err, "invalid_value", "label",
				  "label must be a string of at most %d characters", SRV_MAX_LABEL_CHARS);
			goto out;
		}
		*label = json_string_value(jl);
	}
	json_t *jobs = json_object_get(*root, "jobs");
	json_t *base = json_object_get(*root, "base");
	json_t *sweep = json_object_get(*root, "sweep_csv");
	if (jobs && (base || sweep)) {
		srv_error(err, "invalid_value", NULL, "give either jobs or base with sweep_csv, not both");
		goto out;
	}
	if (jobs) {
		if (!json_is_array(jobs) || json_array_size(jobs) == 0) {
			srv_error(err, "invalid_value", "jobs",
				  "jobs must be a non-empty array of "
				  "job requests");
			goto out;
		}
		if (json_array_size(jobs) > SRV_MAX_BATCH_CASES) {
			srv_error(err, "limit_exceeded", "jobs", "a batch holds at most %d cases",
				  SRV_MAX_BATCH_CASES);
			goto out;
		}
		size_t i;
		json_array_foreach(jobs, i, v)
		{
			json_incref(v);
			if (batch_add(bc, v, NULL, err) != 0)
				goto out;
		}
	} else if (base || sweep) {
		if (!json_is_object(base)) {
			srv_error(err, base ? "invalid_value" : "missing_field", "base",
				  "base must be a job request object");
			goto out;
		}
		if (!json_is_string(sweep)) {
			srv_error(err, sweep ? "invalid_value" : "missing_field", "sweep_csv",
				  "sweep_csv must be a string of CSV text");
			goto out;
		}
		if (batch_sweep(base, json_string_value(sweep), json_string_length(sweep), bc, err) != 0)
			goto out;
	} else {
		srv_error(err, "missing_field", "jobs", "a batch needs jobs, or base and sweep_csv");
		goto out;
	}

	result = 0;
out:
	return result;
}

/* Validates every case of bc as a job (api/, the uploads it names, fetched from a shared store
 * first, the cost cap) into
 * specs[] (*nspec of them filled, the caller frees them) and the store's cases[], which
 * borrow from specs and bc. 0, or -1 with *err naming the case. */
static int batch_prepare(store *st, const srv_config *cfg, const srv_tenant *t,
			 const batch_cases *bc, api_job_spec *specs, store_batch_case *cases,
			 int *nspec, api_error *err)
{
	int result = -1;
	for (int i = 0; i < bc->n; i++) {
		char *text = json_dumps(bc->reqs[i], JSON_COMPACT);
		if (!text) {
			srv_error(err, "invalid_value", bc->columns ? "sweep_csv" : "jobs",
				  "case %d cannot be serialised (is it an object?)", i + 1);
			goto out;
		}
		int rc = api_job_prepare(text, strlen(text), &specs[i], err);
		free(text);
		if (rc != 0) {
			batch_case_error(err, bc, i);
			goto out;
		}
		*nspec = i + 1;
		char uploads[SRV_MAX_FSPATH + 16];
		snprintf(uploads, sizeof uploads, "%s/uploads", cfg->data_dir);
		int up = srv_upload_ensure(st, specs[i].canonical, uploads);
		if (up != STORE_OK && up != STORE_ENOTFOUND) {
			srv_store_error(err, up, "cannot fetch the upload from the store");
			goto out;
		}
		/* another key's upload is answered as a missing one */
		if (api_job_check_uploads(&specs[i], uploads, err) != 0 ||
		    srv_tenant_upload(st, t, specs[i].canonical, err) != 0) {
			batch_case_error(err, bc, i);
			goto out;
		}
		if (specs[i].cost > cfg->job_cost_max) {
			srv_error(err, "too_costly", "params",
				  "the %s job would take about %.3g s, above this server's limit "
				  "of %.3g s",
				  specs[i].kind, specs[i].cost, cfg->job_cost_max);
			batch_case_error(err, bc, i);
			goto out;
		}
		cases[i].kind = specs[i].kind;
		cases[i].cache_key = specs[i].cache_key;
		cases[i].canonical = specs[i].canonical;
		cases[i].label = specs[i].label;
		cases[i].inputs = bc->inputs[i];
		cases[i].cost_s = specs[i].cost;
	}
	result = 0;
out:
	return result;
}

int srv_batch_submit(store *st, const srv_config *cfg, srv_tenant *t, const char *body,
		     size_t len, char id[40], int *n_cases, int *n_new, int *n_cached,
		     api_error *err)
{
	int result = -1;
	json_t *root = NULL;
	batch_cases bc;
	api_job_spec *specs = NULL;
	store_batch_case *cases = NULL;
	int nspec = 0;
	const char *label = NULL;

	memset(&bc, 0, sizeof bc);
	id[0] = '\0';
	*n_cases = *n_new = *n_cached = 0;
	if (batch_read(body, len, &root, &label, &bc, err) != 0)
		goto out;
	specs = calloc((size_t)bc.n, sizeof *specs);
	cases = calloc((size_t)bc.n, sizeof *cases);
	if (!specs || !cases) {
		srv_error(err, "out_of_memory", NULL, "out of memory");
		goto out;
	}
	if (batch_prepare(st, cfg, t, &bc, specs, cases, &nspec, err) != 0)
		goto out;
	/* the key's budgets: every case counts (a cached one too: its owner waits on it) */
	double cost = 0;
	for (int i = 0; i < bc.n; i++)
		cost += cases[i].cost_s;
	if (t && srv_budget_check(st, t, cost, bc.n, err) != 0)
		goto out;
	char *columns = bc.columns ? json_dumps(bc.columns, JSON_COMPACT) : NULL;
	int rc = store_batch_submit_owned(st, t ? t->key_id : NULL, label, columns, cases, bc.n,
					  cfg->batch_queue_max, id, n_new, n_cached);
	free(columns);
	if (rc != STORE_OK) {
		srv_store_error(err, rc, "cannot queue the batch");
		if (rc == STORE_EFULL)
			snprintf(err->message, sizeof err->message,
				 "the batch queue cannot take %d more jobs (at most %lld queued); "
				 "retry later",
				 bc.n, cfg->batch_queue_max);
		goto out;
	}
	*n_cases = bc.n;
	result = 0;
out:
	for (int i = 0; i < nspec; i++)
		api_job_spec_free(&specs[i]);
	free(specs);
	free(cases);
	batch_cases_free(&bc);
	json_decref(root);
	return result;
}

/* ---- Rendering ------------------------------------------------------------------------ */

static const char *batch_status(const long long n[JOB_NSTATES], int total)
{
	if (n[JOB_QUEUED] == total)
		return "queued";
	if (n[JOB_QUEUED] || n[JOB_RUNNING])
		return "running";
	if (n[JOB_SUCCEEDED] == total)
		return "succeeded";
	return n[JOB_FAILED] ? "failed" : "cancelled";
}

/* 1 when a spreadsheet would take the cell for a formula (OWASP CSV injection: a cell
 * starting with = + - @, tab or carriage return) and it is not simply a number: "-2.5" and
 * "+1e3" stay numbers, "=HYPERLINK(...)" and "-2+3" do not. */
static int csv_formula(const char *s)
{
	if (!strchr("=+-@\t\r", s[0]) || s[0] == '\0')
		return 0;
	char *end = NULL;
	(void)strtod(s, &end);
	return !(s[0] == '-' || s[0] == '+') || end == s || *end != '\0';
}

/* A CSV cell: quoted when it holds a comma, quote or line break; one a spreadsheet would
 * run as a formula is quoted and prefixed with ' (OWASP), so it shows as the text sent. */
static void csv_cell(FILE *f, const char *s, int first)
{
	if (!first)
		fputc(',', f);
	if (!s)
		return;
	int formula = csv_formula(s);
	if (formula || strpbrk(s, ",\"\r\n")) {
		fputc('"', f);
		if (formula)
			fputc('\'', f);
		for (; *s; s++) {
			if (*s == '"')
				fputc('"', f);
			fputc(*s == '\r' || *s == '\n' ? ' ' : *s, f);
		}
		fputc('"', f);
	} else {
		fputs(s, f);
	}
}

static void csv_json(FILE *f, json_t *v)
{
	char buf[64];
	fputc(',', f);
	if (json_is_integer(v)) {
		fprintf(f, "%lld", (long long)json_integer_value(v));
	} else if (json_is_real(v)) {
		snprintf(buf, sizeof buf, "%.12g", json_real_value(v));
		fputs(buf, f);
	} else if (json_is_string(v)) {
		csv_cell(f, json_string_value(v), 1);
	} else if (json_is_boolean(v)) {
		fputs(json_is_true(v) ? "true" : "false", f);
	}
}

static json_t *batch_time(long long ms)
{
	char buf[40];
	srv_iso8601(ms, buf, sizeof buf);
	return json_string(buf);
}

/* Headline of a succeeded item, stored or computed now from its result. New reference. */
static json_t *batch_item_headline(store *st, const store_batch_item *it)
{
	json_error_t je;
	char *text = NULL, *res = NULL;
	if (it->state != JOB_SUCCEEDED)
		return NULL;
	if (it->headline)
		return json_loads(it->headline, 0, &je);
	if (store_result_get(st, it->job_id, &res) == STORE_OK)
		text = srv_headline(it->kind, res);
	free(res);
	json_t *h = text ? json_loads(text, 0, &je) : NULL;
	free(text);
	return h;
}

/* The batch as JSON: its state from its items' and each item. New string, or NULL (out of
 * memory). */
static char *batch_json(const store_batch *b, const store_batch_item *items, int n,
			json_t *columns)
{
	long long counts[JOB_NSTATES] = {0};
	double progress = 0;
	json_error_t je;
	json_t *o = NULL;
	int ncol = json_is_array(columns) ? (int)json_array_size(columns) : 0;
	int ncached = 0;
	for (int i = 0; i < n; i++) {
		if (items[i].state >= 0 && items[i].state < JOB_NSTATES)
			counts[items[i].state]++;
		progress += items[i].state == JOB_SUCCEEDED ? 1.0 : items[i].progress;
		ncached += items[i].cached;
	}
	char self[80], csvl[96];
	snprintf(self, sizeof self, "/api/v1/batches/%s", b->id);
	snprintf(csvl, sizeof csvl, "/api/v1/batches/%s?format=csv", b->id);
	json_t *jobs = json_array();
	for (int i = 0; jobs && i < n; i++) {
		const store_batch_item *it = &items[i];
		char jself[80];
		snprintf(jself, sizeof jself, "/api/v1/jobs/%s", it->job_id);
		json_t *j =
		    json_pack("{s:i, s:s, s:s, s:s, s:f, s:b, s:s}", "index", it->index, "id",
			      it->job_id, "kind", it->kind, "status", store_state_name(it->state),
			      "progress", it->state == JOB_SUCCEEDED ? 1.0 : it->progress, "cached",
			      it->cached, "self", jself);
		if (!j)
			continue;
		if (it->inputs && ncol) {
			json_t *in = json_loads(it->inputs, 0, &je), *m = json_object();
			for (int c = 0; json_is_array(in) && m && c < ncol; c++)
				json_object_set(m,
						json_string_value(json_array_get(columns, (size_t)c)),
						json_array_get(in, (size_t)c));
			json_object_set_new(j, "inputs", m ? m : json_null());
			json_decref(in);
		}
		if (it->error_code[0] && (it->state == JOB_FAILED || it->state == JOB_CANCELLED))
			json_object_set_new(j, "error",
					    json_pack("{s:s, s:s}", "code", it->error_code, "message",
						      it->error_message ? it->error_message : ""));
		json_array_append_new(jobs, j);
	}
	o = json_pack("{s:s, s:s, s:f, s:o, s:i, s:i, s:{s:I, s:I, s:I, s:I, s:I}, s:O?,"
		      " s:o, s:{s:s, s:s}}",
		      "id", b->id, "status", batch_status(counts, n), "progress",
		      n ? progress / n : 1.0, "created_at", batch_time(b->created_ms), "total", n,
		      "cached", ncached, "counts", "queued", (json_int_t)counts[JOB_QUEUED],
		      "running", (json_int_t)counts[JOB_RUNNING], "succeeded",
		      (json_int_t)counts[JOB_SUCCEEDED], "failed", (json_int_t)counts[JOB_FAILED],
		      "cancelled", (json_int_t)counts[JOB_CANCELLED], "columns", columns, "jobs",
		      jobs ? jobs : json_array(), "links", "self", self, "csv", csvl);
	if (o && b->label)
		json_object_set_new(o, "label", json_string(b->label));
	char *text = o ? json_dumps(o, JSON_COMPACT | JSON_REAL_PRECISION(12)) : NULL;
	json_decref(o);
	return text;
}

/* The batch's summary table as CSV. New string, or NULL (out of memory). */
static char *batch_csv(store *st, const store_batch_item *items, int n, json_t *columns)
{
	json_error_t je;
	char *buf = NULL;
	size_t blen = 0;
	int ncol = json_is_array(columns) ? (int)json_array_size(columns) : 0;

	/* CSV: index, job_id, kind, status, cached, the sweep columns, the headline columns of
	 * the kinds present (table order, each once), error */
	const char *hcols[SRV_MAX_HEADLINE_COLUMNS];
	int nh = 0;
	for (size_t k = 0; api_kind_at(k); k++) {
		const char *kind = api_kind_at(k);
		const api_headline *hl = api_kind_headlines(kind);
		int present = 0;
		for (int i = 0; i < n && !present; i++)
			present = strcmp(items[i].kind, kind) == 0;
		for (int j = 0; present && hl && hl[j].column && nh < SRV_MAX_HEADLINE_COLUMNS; j++) {
			int dup = 0;
			for (int h = 0; h < nh && !dup; h++)
				dup = strcmp(hcols[h], hl[j].column) == 0;
			if (!dup)
				hcols[nh++] = hl[j].column;
		}
	}
	FILE *f = open_memstream(&buf, &blen);
	if (!f)
		return NULL;
	fputs("index,job_id,kind,status,cached", f);
	for (int c = 0; c < ncol; c++)
		csv_cell(f, json_string_value(json_array_get(columns, (size_t)c)), 0);
	for (int h = 0; h < nh; h++)
		csv_cell(f, hcols[h], 0);
	fputs(",error\n", f);
	for (int i = 0; i < n; i++) {
		const store_batch_item *it = &items[i];
		fprintf(f, "%d,%s,%s,%s,%s", it->index, it->job_id, it->kind, store_state_name(it->state),
			it->cached ? "true" : "false");
		json_t *in = it->inputs ? json_loads(it->inputs, 0, &je) : NULL;
		for (int c = 0; c < ncol; c++)
			csv_cell(f, json_string_value(json_array_get(in, (size_t)c)), 0);
		json_decref(in);
		json_t *h = batch_item_headline(st, it);
		for (int k = 0; k < nh; k++) {
			json_t *v = json_object_get(h, hcols[k]);
			if (v)
				csv_json(f, v);
			else
				fputc(',', f);
		}
		json_decref(h);
		csv_cell(f, it->error_message && it->state != JOB_SUCCEEDED ? it->error_message : NULL, 0);
		fputc('\n', f);
	}
	if (fclose(f) != 0) {
		free(buf);
		return NULL;
	}
	return buf;
}

int srv_batch_render(store *st, const char *id, int csv, char **out, api_error *err)
{
	store_batch b;
	store_batch_item *items = NULL;
	int n = 0;
	json_error_t je;

	*out = NULL;
	int rc = store_batch_get(st, id, &b, &items, &n);
	if (rc != STORE_OK) {
		srv_store_error(err, rc, "batch");
		if (rc == STORE_ENOTFOUND)
			snprintf(err->message, sizeof err->message, "no batch %s", id);
		return -1;
	}
	json_t *columns = b.columns ? json_loads(b.columns, 0, &je) : NULL;
	*out = csv ? batch_csv(st, items, n, columns) : batch_json(&b, items, n, columns);
	if (!*out)
		srv_error(err, "out_of_memory", NULL, "out of memory");
	json_decref(columns);
	store_batch_free(&b, items, n);
	return *out ? 0 : -1;
}
