/* api/util.c: small helpers shared by api/: field paths, allocation through jansson's
 * allocator, capped growable buffers, UTF-8 truncation. */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api_int.h"
#include "whirlid.h"

void api_path_init(api_path *p, const char *root)
{
	snprintf(p->s, sizeof p->s, "%s", root ? root : "");
	p->n = strlen(p->s);
}

/* Appends text, truncating at the buffer's end. */
static size_t path_append(api_path *p, const char *text)
{
	size_t old = p->n, room = sizeof p->s - 1 - p->n, n = strlen(text);
	if (n > room)
		n = room;
	memcpy(p->s + p->n, text, n);
	p->n += n;
	p->s[p->n] = '\0';
	return old;
}

size_t api_path_key(api_path *p, const char *key)
{
	size_t old = p->n;
	if (!*key)
		return old; /* the scalar item of an array row: its path is the index */
	if (p->n)
		path_append(p, ".");
	path_append(p, key);
	return old;
}

size_t api_path_index(api_path *p, size_t i)
{
	char b[32];
	snprintf(b, sizeof b, "[%zu]", i);
	return path_append(p, b);
}

void api_path_pop(api_path *p, size_t len)
{
	if (len < sizeof p->s) {
		p->n = len;
		p->s[len] = '\0';
	}
}

void *api_malloc(size_t n)
{
	json_malloc_t m;
	json_free_t f;
	json_get_alloc_funcs(&m, &f);
	return m(n ? n : 1);
}

void *api_calloc(size_t count, size_t size)
{
	if (size && count > SIZE_MAX / size)
		return NULL;
	void *p = api_malloc(count * size);
	if (p)
		memset(p, 0, count * size > 0 ? count * size : 1);
	return p;
}

void api_free(void *p)
{
	json_malloc_t m;
	json_free_t f;
	if (!p)
		return;
	json_get_alloc_funcs(&m, &f);
	f(p);
}

char *api_strdup(const char *s)
{
	size_t n = strlen(s) + 1;
	char *d = api_malloc(n);
	if (d)
		memcpy(d, s, n);
	return d;
}

void api_buf_init(api_buf *b, size_t max)
{
	b->s = NULL;
	b->len = b->cap = 0;
	b->max = max;
	b->failed = 0;
}

static int buf_reserve(api_buf *b, size_t extra)
{
	if (b->failed)
		return -1;
	if (extra > b->max || b->len + extra + 1 > b->max) {
		b->failed = 1;
		return -1;
	}
	size_t need = b->len + extra + 1;
	if (need <= b->cap)
		return 0;
	size_t cap = b->cap ? b->cap : 256;
	while (cap < need)
		cap *= 2;
	if (cap > b->max)
		cap = b->max;
	char *s = realloc(b->s, cap);
	if (!s) {
		b->failed = 1;
		return -1;
	}
	b->s = s;
	b->cap = cap;
	return 0;
}

int api_buf_append(api_buf *b, const char *s, size_t n)
{
	if (buf_reserve(b, n) != 0)
		return -1;
	memcpy(b->s + b->len, s, n);
	b->len += n;
	b->s[b->len] = '\0';
	return 0;
}

int api_buf_printf(api_buf *b, const char *fmt, ...)
{
	va_list ap;
	char small[256];
	va_start(ap, fmt);
	int w = vsnprintf(small, sizeof small, fmt, ap);
	va_end(ap);
	if (w < 0) {
		b->failed = 1;
		return -1;
	}
	if ((size_t)w < sizeof small)
		return api_buf_append(b, small, (size_t)w);
	if (buf_reserve(b, (size_t)w) != 0)
		return -1;
	va_start(ap, fmt);
	vsnprintf(b->s + b->len, (size_t)w + 1, fmt, ap);
	va_end(ap);
	b->len += (size_t)w;
	return 0;
}

char *api_buf_steal(api_buf *b)
{
	char *s = NULL;
	if (!b->failed && buf_reserve(b, 0) == 0) {
		s = b->s;
		b->s = NULL;
	}
	api_buf_free(b);
	return s;
}

void api_buf_free(api_buf *b)
{
	free(b->s);
	b->s = NULL;
	b->len = b->cap = 0;
}

void api_utf8_trim(char *s)
{
	size_t n = strlen(s), i = n, cont = 0;
	/* walk back over continuation bytes to the lead byte of the last sequence */
	while (i > 0 && ((unsigned char)s[i - 1] & 0xC0) == 0x80 && cont < 4)
		i--, cont++;
	if (i == 0)
		return;
	unsigned char lead = (unsigned char)s[i - 1];
	size_t want = lead < 0x80	      ? 1
		      : (lead & 0xE0) == 0xC0 ? 2
		      : (lead & 0xF0) == 0xE0 ? 3
		      : (lead & 0xF8) == 0xF0 ? 4
					      : 0;
	if (lead < 0x80) {
		if (cont)
			s[i] = '\0'; /* stray continuation bytes */
		return;
	}
	if (want != cont + 1)
		s[i - 1] = '\0';
}

json_t *api_json_doubles(const double *x, size_t n, double scale)
{
	json_t *a = json_array();
	for (size_t i = 0; a && i < n; i++) {
		double v = x[i] * scale;
		if (json_array_append_new(a, isfinite(v) ? json_real(v) : json_null()) != 0) {
			json_decref(a);
			return NULL;
		}
	}
	return a;
}

json_t *api_orbit_spectrum_json(const double *t, const double *x, const double *y, int n, double t_start)
{
	json_t *o = NULL;
	double *f = NULL, *p = NULL;
	size_t nf = 0;
	int i0 = 0;
	while (i0 < n && t[i0] < t_start)
		i0++;
	int m = n - i0;
	double span = m > 1 ? t[n - 1] - t[i0] : 0;
	/* segments of half the window: three of them with the overlap */
	if (m < 16 || !(span > 0) ||
	    eng_whirlid_orbit_spectrum(x + i0, y + i0, (size_t)m, (m - 1) / span, 2.0 / span, &f, &p, &nf) != ENG_OK)
		goto out;
	o = json_pack("{s:s,s:o,s:o}", "of", "x + i y from window_start_s (Welch, Hann): forward > 0, backward < 0",
		      "frequency_hz", api_json_doubles(f, nf, 1.0), "psd_m2_hz", api_json_doubles(p, nf, 1.0));
out:
	free(f);
	free(p);
	return o;
}

void api_ignore_path(json_t *list, int cond, const char *what, int i, int *oom)
{
	char path[96];
	if (!cond)
		return;
	if (i < 0)
		snprintf(path, sizeof path, "%s", what);
	else
		snprintf(path, sizeof path, "model.components[%d]%s", i, what);
	if (json_array_append_new(list, json_string(path)) != 0)
		*oom = 1;
}

int api_end1_set(const eng_end1 *e)
{
	return e->fixed || e->mass != 0 || e->stiffness != 0 || e->damping != 0;
}
