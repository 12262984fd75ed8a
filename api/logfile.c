/* api/logfile.c: streaming CSV and LAS 2.0 parser (see logfile.h): a capped line reader, one
 * row routine for both formats, the upload inspection of api.h and the column reader. */
#include "logfile.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/mman.h>
#include <sys/stat.h>

#include "api_int.h"

#define LOG_CHUNK 65536u /* bytes read at a time */
/* The reader's buffer starts at two chunks and doubles, as long lines need, up to one line
 * and one chunk: a log of short lines (all of them in practice) never maps a megabyte. */
#define LOG_BUF_START (2 * LOG_CHUNK + 1)
#define LOG_BUF_MAX   (API_LOG_MAX_LINE_BYTES + LOG_CHUNK + 1)
#define LOG_ECHO      40 /* characters of an offending field quoted in a message */

/* ---- A line reader with a cap: the buffer never grows past one line and one chunk ---- */
typedef struct {
	FILE *f;
	char *buf;
	size_t cap, len, pos, scanned;
	int eof;
	size_t lineno; /* 1-based number of the line last returned */
} log_reader;

/* f: an open stream the reader takes (closed by lr_close, or here on failure). */
static int lr_open(log_reader *r, FILE *f, api_error *err)
{
	memset(r, 0, sizeof *r);
	r->f = f;
	if (!r->f) {
		api_error_set(err, 500, "io_error", "", "the log cannot be opened: %s", strerror(errno));
		return -1;
	}
	r->cap = LOG_BUF_START;
	r->buf = malloc(r->cap);
	if (!r->buf) {
		fclose(r->f);
		r->f = NULL;
		api_error_set(err, 500, "out_of_memory", "", "out of memory reading the log");
		return -1;
	}
	return 0;
}

static void lr_close(log_reader *r)
{
	if (r->f)
		fclose(r->f);
	free(r->buf);
	memset(r, 0, sizeof *r);
}

/* The next line, NUL-terminated in the reader's buffer (writable until the next call), its
 * CR LF or LF end removed. 1: a line; 0: end of file; -1: error in err. */
static int lr_next(log_reader *r, char **line, size_t *len, api_error *err)
{
	for (;;) {
		char *nl = memchr(r->buf + r->scanned, '\n', r->len - r->scanned);
		if (nl || (r->eof && r->pos < r->len)) {
			size_t end = nl ? (size_t)(nl - r->buf) : r->len;
			size_t n = end - r->pos;
			r->lineno++;
			if (n > API_LOG_MAX_LINE_BYTES) {
				api_error_set(err, 422, "limit_exceeded", "",
					      "line %zu of the log is longer than %u bytes", r->lineno,
					      API_LOG_MAX_LINE_BYTES);
				return -1;
			}
			*line = r->buf + r->pos;
			r->buf[end] = '\0';
			if (n && (*line)[n - 1] == '\r')
				(*line)[--n] = '\0';
			*len = n;
			r->pos = r->scanned = nl ? end + 1 : r->len;
			return 1;
		}
		if (r->eof)
			return 0;
		if (r->len - r->pos > API_LOG_MAX_LINE_BYTES) {
			api_error_set(err, 422, "limit_exceeded", "",
				      "line %zu of the log is longer than %u bytes", r->lineno + 1,
				      API_LOG_MAX_LINE_BYTES);
			return -1;
		}
		memmove(r->buf, r->buf + r->pos, r->len - r->pos);
		r->len -= r->pos;
		r->scanned = r->len;
		r->pos = 0;
		/* Room for a chunk: a line longer than the buffer grows it (the check above keeps
		 * len <= API_LOG_MAX_LINE_BYTES, so at LOG_BUF_MAX a chunk always fits). */
		if (r->cap - 1 - r->len < LOG_CHUNK && r->cap < LOG_BUF_MAX) {
			size_t nc = 2 * r->cap - 1 > LOG_BUF_MAX ? LOG_BUF_MAX : 2 * r->cap - 1;
			char *nb = realloc(r->buf, nc);
			if (!nb) {
				api_error_set(err, 500, "out_of_memory", "", "out of memory reading the log");
				return -1;
			}
			r->buf = nb;
			r->cap = nc;
		}
		size_t got = fread(r->buf + r->len, 1, r->cap - 1 - r->len, r->f);
		if (got == 0) {
			if (ferror(r->f)) {
				api_error_set(err, 500, "io_error", "", "reading the log failed at line %zu",
					      r->lineno + 1);
				return -1;
			}
			r->eof = 1;
		}
		r->len += got;
	}
}

/* ---- Small text helpers ---------------------------------------------------------------- */
static int is_blank(char c)
{
	return c == ' ' || c == '\t';
}

static void trim(char **s, char **e)
{
	while (*s < *e && is_blank(**s))
		(*s)++;
	while (*e > *s && is_blank((*e)[-1]))
		(*e)--;
}

/* Copies [s, e) into out[n] with at most LOG_ECHO characters, control bytes as '?'. */
static void echo(const char *s, const char *e, char *out, size_t n)
{
	size_t k = 0;
	for (; s < e && k + 4 < n && k < LOG_ECHO; s++)
		out[k++] = (unsigned char)*s < 0x20 || (unsigned char)*s == 0x7f ? '?' : *s;
	if (s < e && k + 4 < n) {
		memcpy(out + k, "...", 3);
		k += 3;
	}
	out[k] = '\0';
}

/* The plain decimal number at the start of [c, e): [sign] digits [. digits] [e [sign] digits],
 * so "nan", "inf" and hex are refused. *stop gets the first character past it. Numbers of at
 * most 19 significant digits that fit 2^53 with a power of ten up to 22 take Clinger's fast
 * path (one correctly rounded multiplication or division of two exact doubles, hence the same
 * value strtod gives) into *v: 0. 1: a number that needs strtod (*v not set); -2: no number. */
static int number_head(const char *c, const char *e, double *v, const char **stop)
{
	static const double p10[23] = {1e0,  1e1,  1e2,	 1e3,  1e4,  1e5,  1e6,	 1e7,  1e8,  1e9,  1e10, 1e11,
				       1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
	int neg = 0, ndig = 0, sig = 0, frac = 0, exact = 1;
	uint64_t m = 0;
	if (c < e && (*c == '+' || *c == '-'))
		neg = *c++ == '-';
	/* At most 19 digits in all (every number a log writes): they fit m exactly whatever the
	 * leading zeros, and the loop needs no test but the digit's. More digits: counted one by
	 * one below, the significant ones up to 19. */
	const char *d0 = c;
	for (; c < e && (unsigned)(*c - '0') < 10u; c++)
		m = 10 * m + (uint64_t)(*c - '0');
	ndig = (int)(c - d0 < 20 ? c - d0 : 20);
	if (ndig <= 19 && c < e && *c == '.') {
		const char *f0 = ++c;
		for (; c < e && (unsigned)(*c - '0') < 10u; c++)
			m = 10 * m + (uint64_t)(*c - '0');
		frac = (int)(c - f0 < 20 ? c - f0 : 20);
		ndig += frac;
	}
	if (ndig > 19) {
		c = d0;
		m = 0;
		ndig = frac = 0;
		for (; c < e && *c >= '0' && *c <= '9'; c++, ndig++) {
			if (m == 0 && *c == '0')
				continue;
			if (++sig <= 19)
				m = 10 * m + (uint64_t)(*c - '0');
			else
				exact = 0;
		}
		if (c < e && *c == '.') {
			for (c++; c < e && *c >= '0' && *c <= '9'; c++, ndig++) {
				frac++;
				if (m == 0 && *c == '0')
					continue;
				if (++sig <= 19)
					m = 10 * m + (uint64_t)(*c - '0');
				else
					exact = 0;
			}
		}
	}
	if (ndig == 0)
		return -2;
	long ex = 0;
	if (c < e && (*c == 'e' || *c == 'E')) {
		int eneg = 0, edig = 0;
		c++;
		if (c < e && (*c == '+' || *c == '-'))
			eneg = *c++ == '-';
		for (; c < e && *c >= '0' && *c <= '9'; c++, edig++)
			if (ex < 100000)
				ex = 10 * ex + (*c - '0');
		if (edig == 0)
			return -2;
		if (eneg)
			ex = -ex;
	}
	*stop = c;
	long e10 = ex - frac;
	if (exact && m <= (1ULL << 53) && e10 >= -22 && e10 <= 22) {
		double x = (double)m;
		x = e10 >= 0 ? x * p10[e10] : x / p10[-e10];
		*v = neg ? -x : x;
		return 0;
	}
	return 1;
}

/* A plain decimal number (number_head) filling [s, e), surrounding blanks allowed; those
 * off the fast path go to strtod. 0, -1 empty, -2 not a number. */
static int parse_number(char *s, char *e, double *v)
{
	trim(&s, &e);
	if (s == e)
		return -1;
	const char *stop = s;
	int rc = number_head(s, e, v, &stop);
	if (rc < 0 || stop != e)
		return -2;
	if (rc == 0)
		return 0;
	char save = *e, *end;
	*e = '\0';
	double x = strtod(s, &end);
	*e = save;
	if (end != e || !isfinite(x))
		return -2;
	*v = x;
	return 0;
}

/* Copies [s, e) into dst[cap] when it fits; -1 when too long. */
static int copy_text(char *dst, size_t cap, const char *s, const char *e)
{
	size_t n = (size_t)(e - s);
	if (n >= cap)
		return -1;
	memcpy(dst, s, n);
	dst[n] = '\0';
	return 0;
}

/* ---- The parse state shared by the scan and the reader --------------------------------- */
typedef struct {
	api_log_info info;
	int columns_cap;
	int scan;		       /* convert and check every field */
	int slot[API_LOG_MAX_COLUMNS]; /* reader: where column j goes, -1 not read */
	int nread;
	double **data; /* reader: nread arrays */
	size_t data_cap, max_rows;
	size_t file_bytes; /* the log's size, for the first guess of the row count */
	size_t header_line;
	size_t head_rows; /* reader: stop, successfully, after this many data rows (0: read all) */
	api_log_row_fn row_fn; /* scan: given every data row, converted (api_log_scan_stream) */
	void *row_arg;
	double row[API_LOG_MAX_COLUMNS];
} log_ctx;

static int bad_log(api_error *err, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static int bad_log(api_error *err, const char *fmt, ...)
{
	char msg[sizeof err->message];
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(msg, sizeof msg, fmt, ap);
	va_end(ap);
	api_error_set(err, 422, "invalid_log", "", "%s", msg);
	return -1;
}

static int add_column(log_ctx *c, const char *ns, const char *ne, const char *us, const char *ue, size_t line,
		      int col, api_error *err)
{
	char txt[64];
	if (c->info.ncolumns >= API_LOG_MAX_COLUMNS) {
		api_error_set(err, 422, "limit_exceeded", "", "line %zu: the log has more than %d columns",
			      line, API_LOG_MAX_COLUMNS);
		return -1;
	}
	if (ns == ne)
		return bad_log(err, "line %zu, column %d: empty column name", line, col);
	if (c->info.ncolumns == c->columns_cap) {
		int nc = c->columns_cap ? 2 * c->columns_cap : 16;
		api_log_column *p = realloc(c->info.columns, (size_t)nc * sizeof *p);
		if (!p) {
			api_error_set(err, 500, "out_of_memory", "", "out of memory reading the log");
			return -1;
		}
		c->info.columns = p;
		c->columns_cap = nc;
	}
	api_log_column *k = &c->info.columns[c->info.ncolumns];
	memset(k, 0, sizeof *k); /* whole, so that the column store's copy of it is deterministic */
	if (copy_text(k->name, sizeof k->name, ns, ne) != 0) {
		echo(ns, ne, txt, sizeof txt);
		return bad_log(err, "line %zu, column %d: the name \"%s\" is longer than %d characters", line,
			       col, txt, API_LOG_MAX_NAME_CHARS);
	}
	if (copy_text(k->unit, sizeof k->unit, us, ue) != 0) {
		echo(us, ue, txt, sizeof txt);
		return bad_log(err, "line %zu, column %d: the unit \"%s\" is longer than %d characters", line,
			       col, txt, API_LOG_MAX_UNIT_CHARS);
	}
	for (const char *p = k->name; *p; p++)
		if ((unsigned char)*p < 0x20)
			return bad_log(err, "line %zu, column %d: control character in the column name", line,
				       col);
	for (int i = 0; i < c->info.ncolumns; i++)
		if (strcasecmp(c->info.columns[i].name, k->name) == 0)
			return bad_log(err, "line %zu, column %d: the name \"%s\" repeats column %d", line,
				       col, k->name, i + 1);
	c->info.ncolumns++;
	return 0;
}

/* The CSV header: "name", "name [unit]" or "name (unit)", names optionally in quotes. A line
 * of numbers only is a log without its header. */
static int csv_header(log_ctx *c, char *line, size_t len, size_t lineno, api_error *err)
{
	char *end = line + len;
	int numeric = 1;
	for (char *s = line;;) {
		char *e = memchr(s, ',', (size_t)(end - s));
		double v;
		if (!e)
			e = end;
		if (parse_number(s, e, &v) != 0)
			numeric = 0;
		if (e == end)
			break;
		s = e + 1;
	}
	if (numeric)
		return bad_log(err,
			       "line %zu: no header: the first line holds numbers, not column "
			       "names (a CSV log starts with a line of column names)",
			       lineno);
	c->header_line = lineno;
	int col = 0;
	for (char *s = line;;) {
		char *e = memchr(s, ',', (size_t)(end - s));
		if (!e)
			e = end;
		char *ns = s, *ne = e, *us = NULL, *ue = NULL;
		col++;
		trim(&ns, &ne);
		if (ne - ns >= 2 && *ns == '"' && ne[-1] == '"') {
			ns++;
			ne--;
		}
		if (ne > ns && (ne[-1] == ']' || ne[-1] == ')')) {
			char open = ne[-1] == ']' ? '[' : '(';
			char *o = memchr(ns, open, (size_t)(ne - ns));
			if (o) {
				us = o + 1;
				ue = ne - 1;
				ne = o;
				trim(&us, &ue);
				trim(&ns, &ne);
			}
		}
		if (!us)
			us = ue = ns; /* no unit */
		if (add_column(c, ns, ne, us, ue, lineno, col, err) != 0)
			return -1;
		if (e == end)
			break;
		s = e + 1;
	}
	return 0;
}

/* A new array of n bytes for a column, freed with free(). Arrays of megabytes (a column of
 * 10^6 samples is 8 MB) are aligned to and advised for transparent huge pages: filling one
 * then takes a page fault per 2 MiB instead of per 4 KiB, which on a virtual machine was a
 * fifth of the parse. Advice that the kernel refuses changes nothing but the speed. */
static void *huge_alloc(size_t n)
{
	const size_t huge = (size_t)2 << 20;
	void *p = NULL;
	if (n < 2 * huge)
		return malloc(n);
	if (posix_memalign(&p, huge, n) != 0)
		return NULL;
	(void)madvise(p, n & ~(huge - 1), MADV_HUGEPAGE);
	return p;
}

/* Grows the reader's arrays to hold one more row. */
static int grow(log_ctx *c, size_t line_len, api_error *err)
{
	if (c->info.rows < c->data_cap)
		return 0;
	size_t nc = 2 * c->data_cap;
	if (!c->data_cap) {
		/* First guess from the file's size and the first row's length (5 % over), so that
		 * a log of rows of one width is read without copying its arrays around. */
		nc = c->file_bytes / (line_len + 1);
		nc += nc / 20 + 1024;
	}
	if (nc > c->max_rows)
		nc = c->max_rows;
	for (int i = 0; i < c->nread; i++) {
		double *p = c->data[i] ? realloc(c->data[i], nc * sizeof(double)) : huge_alloc(nc * sizeof(double));
		if (!p) {
			api_error_set(err, 500, "out_of_memory", "", "out of memory reading the log");
			return -1;
		}
		c->data[i] = p;
	}
	c->data_cap = nc;
	return 0;
}

/* One data row: CSV (comma separated) or LAS (blank separated). */
static int data_row(log_ctx *c, char *line, size_t len, size_t lineno, int las, api_error *err)
{
	char *s = line, *end = line + len, txt[64];
	int nf = 0, ncol = c->info.ncolumns;
	if (!c->scan && c->info.rows >= c->max_rows) {
		api_error_set(err, 422, "limit_exceeded", "",
			      "the log has more than %zu rows (line %zu); at most %zu are read", c->max_rows,
			      lineno, c->max_rows);
		return -1;
	}
	if (!c->scan && grow(c, len, err) != 0)
		return -1;
	if (las)
		while (s < end && is_blank(*s))
			s++;
	for (;;) {
		char *e;
		if (las) {
			if (s == end)
				break;
			e = s;
			while (e < end && !is_blank(*e))
				e++;
		} else {
			/* The common field, a number on the fast path that ends at the comma or the
			 * line's end, is read in the same pass that finds the comma; anything else
			 * (blanks, strtod's numbers, errors) takes the general route below. */
			const char *stop = s;
			double v;
			if (nf < ncol && (c->scan || c->slot[nf] >= 0) && number_head(s, end, &v, &stop) == 0 &&
			    (stop == end || *stop == ',') && !(c->info.has_null && v == c->info.null_value)) {
				if (!c->scan)
					c->data[c->slot[nf]][c->info.rows] = v;
				else
					c->row[nf] = v;
				nf++;
				if (stop == end)
					break;
				s = (char *)stop + 1;
				continue;
			}
			e = memchr(s, ',', (size_t)(end - s));
			if (!e)
				e = end;
		}
		if (nf < ncol && (c->scan || c->slot[nf] >= 0)) {
			double v;
			int rc = parse_number(s, e, &v);
			const char *name = c->info.columns[nf].name;
			if (rc == -1)
				return bad_log(err, "line %zu, column %d (%s): empty value", lineno, nf + 1,
					       name);
			if (rc == -2) {
				echo(s, e, txt, sizeof txt);
				return bad_log(err, "line %zu, column %d (%s): \"%s\" is not a number",
					       lineno, nf + 1, name, txt);
			}
			if (c->info.has_null && v == c->info.null_value) {
				if (!c->scan)
					return bad_log(err,
						       "line %zu, column %d (%s): null value %g; the "
						       "channel must be complete",
						       lineno, nf + 1, name, v);
				c->info.nulls++;
			}
			if (!c->scan)
				c->data[c->slot[nf]][c->info.rows] = v;
			else
				c->row[nf] = v;
		}
		nf++;
		if (las) {
			s = e;
			while (s < end && is_blank(*s))
				s++;
		} else {
			if (e == end)
				break;
			s = e + 1;
		}
	}
	if (nf != ncol)
		return bad_log(err, "line %zu has %d fields; the header (%s %zu) has %d columns", lineno, nf,
			       las ? "~A at line" : "line", c->header_line, ncol);
	if (c->row_fn && c->row_fn(c->row_arg, &c->info, c->row, err) != 0)
		return -1;
	c->info.rows++;
	return 0;
}

/* ---- LAS 2.0 header lines: "MNEM.UNIT  DATA : DESCRIPTION" ------------------------------ */
typedef struct {
	char *ms, *me, *us, *ue, *ds, *de;
} las_line;

static int las_split(char *line, size_t len, size_t lineno, las_line *l, api_error *err)
{
	char *end = line + len;
	char *dot = memchr(line, '.', len);
	if (!dot)
		return bad_log(err,
			       "line %zu, column 1: a LAS header line needs a '.' after its "
			       "mnemonic",
			       lineno);
	char *colon = NULL;
	for (char *p = end; p > dot; p--)
		if (p[-1] == ':') {
			colon = p - 1;
			break;
		}
	if (!colon)
		return bad_log(err,
			       "line %zu, column %d: a LAS header line needs a ':' before its "
			       "description",
			       lineno, (int)(dot - line) + 2);
	l->ms = line;
	l->me = dot;
	trim(&l->ms, &l->me);
	l->us = dot + 1;
	l->ue = l->us;
	while (l->ue < colon && !is_blank(*l->ue))
		l->ue++;
	l->ds = l->ue;
	l->de = colon;
	trim(&l->ds, &l->de);
	if (l->ms == l->me)
		return bad_log(err, "line %zu, column 1: empty mnemonic", lineno);
	return 0;
}

static int mnem_is(const las_line *l, const char *m)
{
	size_t n = strlen(m);
	return (size_t)(l->me - l->ms) == n && strncasecmp(l->ms, m, n) == 0;
}

/* ---- The one pass over a log ----------------------------------------------------------- */
/* Called once the columns are known (CSV header, LAS ~A): the reader maps its names. */
typedef int (*columns_known_fn)(log_ctx *c, void *arg, api_error *err);

/* One line [s, e) of a LAS ~V, ~W or ~C section: VERS 2.x, WRAP NO, the NULL value, a
 * curve. 0, or the bad_log status with err. */
static int las_header_line(log_ctx *c, char section, char *s, char *e, size_t lineno, int *vers, int *wrap,
			   api_error *err)
{
	char txt[64];
	las_line l;
	int rc;
	*e = '\0';
	if ((rc = las_split(s, (size_t)(e - s), lineno, &l, err)) != 0)
		return rc;
	if (section == 'V' && mnem_is(&l, "VERS")) {
		double v;
		if (parse_number(l.ds, l.de, &v) != 0 || v < 2.0 || v >= 3.0) {
			echo(l.ds, l.de, txt, sizeof txt);
			rc = bad_log(err, "line %zu: LAS version \"%s\" is not supported (2.0 only)",
				     lineno, txt);
			return rc;
		}
		*vers = 1;
	} else if (section == 'V' && mnem_is(&l, "WRAP")) {
		if ((size_t)(l.de - l.ds) != 2 || strncasecmp(l.ds, "NO", 2) != 0) {
			rc = bad_log(err, "line %zu: wrapped LAS (WRAP YES) is not supported",
				     lineno);
			return rc;
		}
		*wrap = 1;
	} else if (section == 'W' && mnem_is(&l, "NULL")) {
		double v;
		if (parse_number(l.ds, l.de, &v) != 0) {
			echo(l.ds, l.de, txt, sizeof txt);
			rc = bad_log(err, "line %zu: the NULL value \"%s\" is not a number", lineno,
				     txt);
			return rc;
		}
		c->info.has_null = 1;
		c->info.null_value = v;
	} else if (section == 'C') {
		if ((rc = add_column(c, l.ms, l.me, l.us, l.ue, lineno, 1, err)) != 0)
			return rc;
	}
	return 0;
}

/* One pass over the log read from f (taken: closed before returning). */
static int log_pass(FILE *f, log_ctx *c, columns_known_fn known, void *arg, api_error *err)
{
	log_reader r;
	char *line;
	size_t len;
	int rc, format = -1, have_header = 0;
	char section = 0;
	int vers = 0, wrap = 0, in_data = 0;
	if (lr_open(&r, f, err) != 0)
		return -1;
	struct stat st;
	if (!c->file_bytes)
		c->file_bytes = fileno(r.f) >= 0 && fstat(fileno(r.f), &st) == 0 && st.st_size > 0
				    ? (size_t)st.st_size : 0;
	while ((rc = lr_next(&r, &line, &len, err)) == 1) {
		if (r.lineno == 1 && len >= 3 && memcmp(line, "\xEF\xBB\xBF", 3) == 0) {
			line += 3; /* a UTF-8 byte order mark, as spreadsheets write */
			len -= 3;
		}
		char *s = line, *e = line + len;
		trim(&s, &e);
		if (s == e || *s == '#')
			continue;
		if (format < 0) {
			format = *s == '~' ? API_LOG_LAS : API_LOG_CSV;
			c->info.format = (api_log_format)format;
		}
		if (format == API_LOG_CSV) {
			if (!have_header) {
				if ((rc = csv_header(c, line, len, r.lineno, err)) != 0 ||
				    (known && (rc = known(c, arg, err)) != 0))
					goto out;
				have_header = 1;
			} else if ((rc = data_row(c, line, len, r.lineno, 0, err)) != 0) {
				goto out;
			} else if (c->head_rows && c->info.rows >= c->head_rows) {
				break;
			}
			continue;
		}
		/* LAS */
		if (*s == '~') {
			char sec = (char)toupper((unsigned char)(s + 1 < e ? s[1] : ' '));
			if (in_data) {
				rc = bad_log(err,
					     "line %zu, column 1: nothing may follow the ~A data "
					     "section in LAS 2.0",
					     r.lineno);
				goto out;
			}
			if (!section && sec != 'V') {
				rc = bad_log(err,
					     "line %zu, column 1: a LAS file starts with its ~V "
					     "section",
					     r.lineno);
				goto out;
			}
			if (section == 'V' && (!vers || !wrap)) {
				rc = bad_log(err, "line %zu: the ~V section lacks %s", r.lineno,
					     !vers ? "VERS" : "WRAP");
				goto out;
			}
			if (sec == 'A') {
				if (c->info.ncolumns == 0) {
					rc = bad_log(err, "line %zu: ~A data before any ~C curve", r.lineno);
					goto out;
				}
				c->header_line = r.lineno;
				if (known && (rc = known(c, arg, err)) != 0)
					goto out;
				in_data = 1;
			}
			section = sec;
			continue;
		}
		if (!section) {
			rc = bad_log(err, "line %zu, column 1: a LAS file starts with its ~V section",
				     r.lineno);
			goto out;
		}
		if (in_data) {
			if ((rc = data_row(c, s, (size_t)(e - s), r.lineno, 1, err)) != 0)
				goto out;
			if (c->head_rows && c->info.rows >= c->head_rows)
				break;
			continue;
		}
		if (section != 'V' && section != 'W' && section != 'C')
			continue; /* ~P, ~O and others: nothing the logs need */
		if ((rc = las_header_line(c, section, s, e, r.lineno, &vers, &wrap, err)) != 0)
			goto out;
	}
	if (rc < 0)
		goto out;
	rc = -1;
	if (format < 0)
		bad_log(err, "the log is empty: no header line");
	else if (format == API_LOG_LAS && !in_data)
		bad_log(err, "line %zu: the LAS file ends before its ~A data section", r.lineno);
	else if (c->info.rows == 0)
		bad_log(err, "line %zu: the log has %s but no data rows", r.lineno,
			format == API_LOG_LAS ? "curves" : "a header");
	else
		rc = 0;
out:
	lr_close(&r);
	return rc < 0 ? -1 : 0;
}

void api_log_info_free(api_log_info *info)
{
	if (!info)
		return;
	free(info->columns);
	memset(info, 0, sizeof *info);
}

int api_log_scan(const char *path, api_log_info *info, api_error *err)
{
	return api_log_scan_stream(fopen(path, "rb"), 0, NULL, NULL, info, err);
}

int api_log_scan_stream(FILE *f, size_t size_hint, api_log_row_fn row, void *arg, api_log_info *info,
			api_error *err)
{
	log_ctx *c = calloc(1, sizeof *c);
	memset(info, 0, sizeof *info);
	if (!c) {
		if (f)
			fclose(f);
		api_error_set(err, 500, "out_of_memory", "", "out of memory reading the log");
		return -1;
	}
	c->scan = 1;
	c->file_bytes = size_hint;
	c->row_fn = row;
	c->row_arg = arg;
	int rc = log_pass(f, c, NULL, NULL, err);
	if (rc == 0)
		*info = c->info;
	else
		api_log_info_free(&c->info);
	free(c);
	return rc;
}

static int dump_cb(const char *buffer, size_t size, void *data)
{
	return api_buf_append(data, buffer, size);
}

int api_log_inspect(const char *path, char **info_json, api_error *err)
{
	api_log_info info;
	int result = -1;
	*info_json = NULL;
	if (api_log_scan(path, &info, err) != 0)
		return -1;
	result = api_log_info_json(&info, info_json, err);
	api_log_info_free(&info);
	return result;
}

int api_log_info_json(const api_log_info *info_, char **info_json, api_error *err)
{
	const api_log_info info = *info_;
	json_t *root = NULL, *cols = NULL;
	api_buf b;
	int result = -1;
	*info_json = NULL;
	api_buf_init(&b, (size_t)API_LOG_MAX_COLUMNS * 256 + 1024);
	if (!(cols = json_array()))
		goto oom;
	for (int i = 0; i < info.ncolumns; i++) {
		json_t *o =
		    json_pack("{s:s,s:s}", "name", info.columns[i].name, "unit", info.columns[i].unit);
		if (!o || json_array_append_new(cols, o) != 0)
			goto oom;
	}
	root = json_pack("{s:s,s:o,s:I}", "format", info.format == API_LOG_LAS ? "las" : "csv", "columns",
			 cols, "rows", (json_int_t)info.rows);
	cols = NULL;
	if (!root || json_dump_callback(root, dump_cb, &b, JSON_COMPACT) != 0 ||
	    !(*info_json = api_buf_steal(&b)))
		goto oom;
	result = 0;
	goto out;
oom:
	/* Names that are not valid UTF-8 make json_string fail too. */
	api_error_set(err, 422, "invalid_log", "",
		      "the log's column names are not valid UTF-8 text (or memory ran out)");
out:
	json_decref(cols);
	json_decref(root);
	api_buf_free(&b);
	return result;
}

/* ---- The column reader ------------------------------------------------------------------ */
typedef struct {
	int n;
	const char *const *names;
	const char *const *paths;
} read_req;

static int map_columns(log_ctx *c, void *arg, api_error *err)
{
	const read_req *q = arg;
	return api_log_map_columns(&c->info, q->n, q->names, q->paths, c->slot, err);
}

int api_log_map_columns(const api_log_info *info, int n, const char *const *names, const char *const *paths,
			int *slot, api_error *err)
{
	for (int j = 0; j < info->ncolumns; j++)
		slot[j] = -1;
	for (int i = 0; i < n; i++) {
		int found = -1;
		const char *p = paths && paths[i] ? paths[i] : "";
		for (int j = 0; j < info->ncolumns && found < 0; j++)
			if (strcasecmp(info->columns[j].name, names[i]) == 0)
				found = j;
		if (found < 0) {
			char have[200];
			size_t k = 0;
			for (int j = 0; j < info->ncolumns && k + 8 < sizeof have; j++) {
				int w = snprintf(have + k, sizeof have - k, "%s%s", j ? ", " : "",
						 info->columns[j].name);
				if (w < 0)
					break;
				k += (size_t)w;
			}
			if (k >= sizeof have)
				memcpy(have + sizeof have - 4, "...", 4);
			api_error_set(err, 422, "invalid_value", p,
				      "%s%scolumn \"%s\" is not in the log (its columns: %s)", p,
				      *p ? ": " : "", names[i], have);
			return -1;
		}
		if (slot[found] >= 0) {
			api_error_set(err, 422, "invalid_value", p,
				      "%s%scolumn \"%s\" is named for two channels", p, *p ? ": " : "",
				      names[i]);
			return -1;
		}
		slot[found] = i;
	}
	return 0;
}

static int read_columns(const char *path, int ncols, const char *const *names, const char *const *paths,
			size_t max_rows, size_t head_rows, double **data, size_t *nrows, api_log_info *info,
			api_error *err);

int api_log_read_columns(const char *path, int ncols, const char *const *names, const char *const *paths,
			 size_t max_rows, double **data, size_t *nrows, api_log_info *info, api_error *err)
{
	return read_columns(path, ncols, names, paths, max_rows, 0, data, nrows, info, err);
}

int api_log_read_head(const char *path, int ncols, const char *const *names, const char *const *paths,
		      size_t rows, double **data, size_t *nrows, api_error *err)
{
	if (rows < 1 || rows > API_LOG_MAX_HEAD_ROWS) {
		for (int i = 0; i < ncols && i < API_LOG_MAX_READ_COLUMNS; i++)
			data[i] = NULL;
		*nrows = 0;
		api_error_set(err, 422, "limit_exceeded", "",
			      "between 1 and %u rows are read from the head of a log (%zu asked)",
			      API_LOG_MAX_HEAD_ROWS, rows);
		return -1;
	}
	return read_columns(path, ncols, names, paths, rows, rows, data, nrows, NULL, err);
}

static int read_columns(const char *path, int ncols, const char *const *names, const char *const *paths,
			size_t max_rows, size_t head_rows, double **data, size_t *nrows, api_log_info *info,
			api_error *err)
{
	int rc = -1;
	log_ctx *c = NULL;
	*nrows = 0;
	if (info)
		memset(info, 0, sizeof *info);
	for (int i = 0; i < ncols; i++)
		data[i] = NULL;
	if (ncols < 1 || ncols > API_LOG_MAX_READ_COLUMNS) {
		api_error_set(err, 422, "limit_exceeded", "",
			      "between 1 and %d channels are read from a "
			      "log (%d asked)",
			      API_LOG_MAX_READ_COLUMNS, ncols);
		return -1;
	}
	if (!(c = calloc(1, sizeof *c))) {
		api_error_set(err, 500, "out_of_memory", "", "out of memory reading the log");
		return -1;
	}
	c->data = data;
	c->nread = ncols;
	c->head_rows = head_rows;
	c->max_rows = max_rows ? max_rows : API_LOG_MAX_ROWS;
	if (c->max_rows > API_LOG_MAX_VALUES / (size_t)ncols)
		c->max_rows = API_LOG_MAX_VALUES / (size_t)ncols;
	read_req q = {ncols, names, paths};
	rc = log_pass(fopen(path, "rb"), c, map_columns, &q, err);
	if (rc == 0) {
		/* Give back the unused tail of the arrays. */
		for (int i = 0; i < ncols; i++) {
			double *p = realloc(data[i], c->info.rows * sizeof(double));
			if (p)
				data[i] = p;
		}
		*nrows = c->info.rows;
		if (info) {
			*info = c->info;
			c->info.columns = NULL;
		}
	} else {
		for (int i = 0; i < ncols; i++) {
			free(data[i]);
			data[i] = NULL;
		}
	}
	api_log_info_free(&c->info);
	free(c);
	return rc;
}
