/* api/params.c: the parameter rows of params.h read, checked, written in canonical form,
 * copied into engine structs and described as JSON Schema; the one quantity reader. */
#include "params.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* How the user wrote v, for messages (the string, or the number with the unit a bare
 * number means: the SI unit, rev/min for an API_P_RPM row). */
static void echo_of(const json_t *v, const api_param *row, char *buf, size_t n)
{
	if ((row->flags & API_P_RPM) && json_is_number(v))
		snprintf(buf, n, "%g rev/min", json_number_value(v));
	else
		api_quantity_echo(v, row->dim, buf, n);
}

/* v of obj[key], NULL when absent (or null and the row says null is absent). */
static const json_t *row_value(const json_t *obj, const api_param *row)
{
	const json_t *v = obj ? json_object_get(obj, row->key) : NULL;
	if (v && json_is_null(v) && (row->flags & (API_P_NULL_ABSENT | API_P_NULL_DEFAULT)))
		v = NULL;
	return v;
}

/* The value x (already SI) against the row's bounds; v is what the user wrote. */
static int check_bounds(const api_param *row, const json_t *v, double x, const char *path, api_error *err)
{
	char echo[96];
	const char *u = (row->flags & API_P_RPM) ? "rev/min" : api_dim_si(row->dim), *sp = *u ? " " : "";
	int open = (row->flags & API_P_LO_OPEN) != 0;
	if (!(row->flags & API_P_NO_LO) && (open ? !(x > row->lo) : !(x >= row->lo))) {
		echo_of(v, row, echo, sizeof echo);
		api_error_set(err, 422, "invalid_value", path, "%s must be %s %g%s%s (got %s)", path,
			      open ? "greater than" : "at least", row->lo, sp, u, echo);
		return -1;
	}
	if (x > row->hi && !(isinf(x) && (row->flags & API_P_RIGID))) {
		echo_of(v, row, echo, sizeof echo);
		api_error_set(err, 422, (row->flags & API_P_HI_INVALID) ? "invalid_value" : "limit_exceeded",
			      path, "%s must be at most %g%s%s (got %s)", path, row->hi, sp, u, echo);
		return -1;
	}
	return 0;
}

/* Absent: the default, or missing_field. */
static int absent(const api_param *row, const char *path, api_error *err)
{
	if (!(row->flags & API_P_REQUIRED))
		return 0;
	if (row->type == API_P_QUANTITY && (row->flags & API_P_RPM))
		api_error_set(err, 422, "missing_field", path,
			      "%s is required (a rotation speed: a number of rev/min, or \"2 Hz\")", path);
	else if (row->type == API_P_QUANTITY && row->dim != API_DIM_NONE)
		api_error_set(err, 422, "missing_field", path, "%s is required (a %s)", path,
			      api_dim_name(row->dim));
	else
		api_error_set(err, 422, "missing_field", path, "%s is required", path);
	return -1;
}

int api_param_value(const json_t *v, const api_param *row, const char *path, double *out, api_error *err)
{
	double x;
	if (row->type == API_P_NUMBER) {
		if (!json_is_number(v) || !isfinite(json_number_value(v))) {
			api_error_set(err, 422, "invalid_value", path, "%s must be a number", path);
			return -1;
		}
		x = api_round_sig(json_number_value(v));
	} else if ((row->flags & API_P_RPM) && json_is_number(v)) {
		x = json_number_value(v); /* rev/min as written (the canonical form keeps it) */
	} else if ((row->flags & API_P_RPM)) {
		double hz = 0;
		if (api_quantity(v, API_DIM_FREQUENCY, API_Q_RPM, path, &hz, err) != 0)
			return -1;
		x = api_round_sig(hz * 60.0);
	} else if (api_quantity(v, row->dim, (row->flags & API_P_RIGID) ? API_Q_RIGID : 0, path, &x, err) !=
		   0) {
		return -1;
	}
	if (check_bounds(row, v, x, path, err) != 0)
		return -1;
	*out = x;
	return 0;
}

int api_param_quantity(const json_t *obj, const api_param *row, api_path *p, double *out, int *present,
		       api_error *err)
{
	const json_t *v = row_value(obj, row);
	size_t old = api_path_key(p, row->key);
	int rc = -1;
	if (present)
		*present = 0;
	if (!v) {
		if ((rc = absent(row, p->s, err)) == 0)
			*out = row->def;
	} else if ((rc = api_param_value(v, row, p->s, out, err)) == 0 && present) {
		*present = 1;
	}
	api_path_pop(p, old);
	return rc;
}

int api_get_quantity(const json_t *obj, const char *key, api_dim dim, unsigned flags, double lo, double hi,
		     double def, api_path *p, double *out, int *present, api_error *err)
{
	const api_param row = {key, API_P_QUANTITY, dim, flags, lo, hi, def, NULL, NULL, API_P_NOWHERE, NULL};
	return api_param_quantity(obj, &row, p, out, present, err);
}

int api_check_quantity(const json_t *v, api_dim dim, unsigned flags, double lo, double hi, const char *path,
		       double *out, api_error *err)
{
	const api_param row = {"", API_P_QUANTITY, dim, flags, lo, hi, 0, NULL, NULL, API_P_NOWHERE, NULL};
	return api_param_value(v, &row, path, out, err);
}

/* v (present) as an integer of row's bounds into *out; the error names path. */
static int param_int_value(const json_t *v, const api_param *row, const char *path, int *out,
			   api_error *err)
{
	double x = json_number_value(v);
	if (!json_is_number(v) || x != floor(x)) {
		api_error_set(err, 422, "invalid_value", path, "%s must be an integer", path);
		return -1;
	}
	if (x < row->lo || x > row->hi) {
		api_error_set(err, 422, x > row->hi ? "limit_exceeded" : "invalid_value", path,
			      "%s must be between %.0f and %.0f (got %.0f)", path, row->lo, row->hi, x);
		return -1;
	}
	*out = (int)x;
	return 0;
}

int api_param_int(const json_t *obj, const api_param *row, api_path *p, int *out, int *present,
		  api_error *err)
{
	const json_t *v = row_value(obj, row);
	size_t old = api_path_key(p, row->key);
	int rc = -1;
	if (present)
		*present = 0;
	if (!v) {
		if ((rc = absent(row, p->s, err)) == 0)
			*out = (int)row->def;
		goto out;
	}
	if (param_int_value(v, row, p->s, out, err) != 0)
		goto out;
	if (present)
		*present = 1;
	rc = 0;
out:
	api_path_pop(p, old);
	return rc;
}

/* "\"free\", \"fixed\"" into list[n]. */
static void word_list(const char *const *words, char *list, size_t n)
{
	list[0] = '\0';
	for (int i = 0; words[i]; i++) {
		size_t k = strlen(list);
		snprintf(list + k, n - k, "%s\"%s\"", i ? ", " : "", words[i]);
	}
}

int api_param_enum(const json_t *obj, const api_param *row, api_path *p, int *out, int *present,
		   api_error *err)
{
	const json_t *v = row_value(obj, row);
	size_t old = api_path_key(p, row->key);
	char list[256];
	int rc = -1;
	if (present)
		*present = 0;
	if (!v) {
		if (!(row->flags & API_P_REQUIRED)) {
			*out = (int)row->def;
			rc = 0;
			goto out;
		}
		word_list(row->words, list, sizeof list);
		api_error_set(err, 422, "missing_field", p->s, "%s is required (one of %s)", p->s, list);
		goto out;
	}
	size_t cap = row->hi > 0 ? (size_t)row->hi : API_ENUM_MAX_LEN;
	if (json_is_string(v) &&
	    (json_string_length(v) > cap || strlen(json_string_value(v)) != json_string_length(v))) {
		api_error_set(err, 422, "limit_exceeded", p->s,
			      "%s must be at most %zu characters, without NUL bytes", p->s, cap);
		goto out;
	}
	if (json_is_string(v))
		for (int i = 0; row->words[i]; i++)
			if (strcmp(json_string_value(v), row->words[i]) == 0) {
				*out = i;
				if (present)
					*present = 1;
				rc = 0;
				goto out;
			}
	word_list(row->words, list, sizeof list);
	api_error_set(err, 422, "invalid_value", p->s, "%s must be one of %s", p->s, list);
out:
	api_path_pop(p, old);
	return rc;
}

/* A BOOL row: true or false (def when absent). */
static int param_bool(const json_t *obj, const api_param *row, api_path *p, int *out, api_error *err)
{
	const json_t *v = row_value(obj, row);
	size_t old = api_path_key(p, row->key);
	int rc = -1;
	if (!v) {
		if ((rc = absent(row, p->s, err)) == 0)
			*out = row->def != 0;
	} else if (!json_is_boolean(v)) {
		api_error_set(err, 422, "invalid_value", p->s, "%s must be true or false", p->s);
	} else {
		*out = json_is_true(v);
		rc = 0;
	}
	api_path_pop(p, old);
	return rc;
}

/* A STRING row: borrowed from obj (or "" when absent and optional). */
static int param_string(const json_t *obj, const api_param *row, api_path *p, const char **out,
			api_error *err)
{
	const json_t *v = row_value(obj, row);
	size_t old = api_path_key(p, row->key);
	int rc = -1;
	if (!v) {
		if ((rc = absent(row, p->s, err)) == 0)
			*out = "";
		goto out;
	}
	if (!json_is_string(v)) {
		api_error_set(err, 422, "invalid_value", p->s, "%s must be a string", p->s);
		goto out;
	}
	if (json_string_length(v) > (size_t)row->hi ||
	    strlen(json_string_value(v)) != json_string_length(v)) {
		api_error_set(err, 422, "limit_exceeded", p->s,
			      "%s must be at most %.0f characters, without NUL bytes", p->s, row->hi);
		goto out;
	}
	*out = json_string_value(v);
	rc = 0;
out:
	api_path_pop(p, old);
	return rc;
}

/* v is an object whose every key is known(key, arg); else 422 "invalid_value" (not an
 * object) or "unknown_field" at the key. */
static int check_object_by(const json_t *v, int (*known)(const char *key, const void *arg), const void *arg,
			   api_path *p, api_error *err)
{
	const char *key;
	json_t *val;
	if (!json_is_object(v)) {
		api_error_set(err, 422, "invalid_value", p->s, "%s must be an object",
			      p->n ? p->s : "the request");
		return -1;
	}
	json_object_foreach((json_t *)v, key, val)
	{
		if (!known(key, arg)) {
			size_t old = api_path_key(p, key);
			api_error_set(err, 422, "unknown_field", p->s, "%s is not a known field", p->s);
			api_path_pop(p, old);
			return -1;
		}
	}
	return 0;
}

static int key_in_list(const char *key, const void *arg)
{
	for (const char *const *k = arg; *k; k++)
		if (strcmp(*k, key) == 0)
			return 1;
	return 0;
}

static int key_in_rows(const char *key, const void *arg)
{
	for (const api_param *r = arg; r->key; r++)
		if (strcmp(r->key, key) == 0)
			return 1;
	return 0;
}

int api_check_object(const json_t *v, const char *const *keys, api_path *p, api_error *err)
{
	return check_object_by(v, key_in_list, keys, p, err);
}

int api_params_check_keys(const api_param *rows, const json_t *v, api_path *p, api_error *err)
{
	return check_object_by(v, key_in_rows, rows, p, err);
}

/* ---- Reading a table --------------------------------------------------------------- */

static const api_param_ext *ext_of(const api_param *r)
{
	return (r->flags & API_P_EXT) ? (const api_param_ext *)(const void *)r->words : NULL;
}

/* The words of an ENUM row (in its api_param_ext when it has one). */
static const char *const *words_of(const api_param *r)
{
	const api_param_ext *x = ext_of(r);
	return x ? x->words : r->words;
}

const json_t *api_pctx_get(const api_pctx *c, const char *key)
{
	for (; c; c = c->up) {
		const json_t *v = c->canon ? json_object_get(c->canon, key) : NULL;
		if (v)
			return v;
	}
	return NULL;
}

/* The index of the word key has in c (0 when it is not read or not one of words). */
static int word_at(const api_pctx *c, const char *key, const char *const *words)
{
	const json_t *v = api_pctx_get(c, key);
	for (int i = 0; json_is_string(v) && words && words[i] && i < API_P_MAX_WORDS; i++)
		if (strcmp(words[i], json_string_value(v)) == 0)
			return i;
	return 0;
}

/* Does row r apply in c (its when_on condition)? */
static int applies(const api_param *r, const api_pctx *c)
{
	const api_param_ext *x = ext_of(r);
	return !x || !x->when_on || ((x->when >> word_at(c, x->when_on, x->on_words)) & 1u);
}

/* Row r as it reads in c: words, required, dimension and the model's bound resolved. */
static api_param effective(const api_param *r, const api_pctx *c)
{
	api_param e = *r;
	const api_param_ext *x = ext_of(r);
	e.flags &= ~(unsigned)API_P_EXT;
	e.words = words_of(r);
	if (x && x->when_on && ((x->required_when >> word_at(c, x->when_on, x->on_words)) & 1u))
		e.flags |= API_P_REQUIRED;
	if (x && x->dim_on)
		e.dim = x->dims[word_at(c, x->dim_on, x->dim_words)];
	if ((r->flags & API_P_HI_LENGTH) && c->model)
		e.hi = eng_model_length(&c->model->m);
	if ((r->flags & API_P_NOT_WITH_MODEL) && c->model)
		e.flags = (e.flags & ~(unsigned)API_P_REQUIRED) | API_P_OPTIONAL;
	return e;
}

static int read_object(const api_param *rows, const json_t *v, api_pctx *up, size_t index, api_path *p,
		       json_t **canon, void *dst, api_error *err);

/* An ARRAY row: lo..hi objects, each by the sub-table; a LIST row: lo..hi scalars, each by
 * sub[0]. Absent and not required: null with NULL_DEFAULT, else the empty array. */
static int read_array(const api_param *row, api_pctx *c, api_path *p, json_t **canon, api_error *err)
{
	const json_t *v = row_value(c->in, row);
	size_t n = json_array_size(v), at_object = p->n, old = api_path_key(p, row->key);
	json_t *arr = NULL, *item = NULL;
	int rc = -1;
	if ((row->flags & API_P_SHAPE_AT_OBJECT) &&
	    (!json_is_array(v) || (double)n < row->lo || (double)n > row->hi)) {
		api_path_pop(p, at_object);
		api_error_set(err, 422, v || (row->flags & API_P_MISSING_INVALID) ? "invalid_value" : "missing_field",
			      p->s, "%s: %s must be an array of between %.0f and %.0f items", p->s, row->key,
			      row->lo, row->hi);
		goto out;
	}
	if (!v && !(row->flags & (API_P_REQUIRED | API_P_MISSING_INVALID))) {
		arr = (row->flags & API_P_NULL_DEFAULT) ? json_null() : json_array();
		rc = arr ? 0 : -1;
		if (!arr)
			goto oom;
		goto out;
	}
	if (!json_is_array(v) || (double)n < row->lo) {
		api_error_set(err, 422, v || (row->flags & API_P_MISSING_INVALID) ? "invalid_value" : "missing_field",
			      p->s, "%s must be an array of between %.0f and %.0f item%s", p->s, row->lo,
			      row->hi, row->hi == 1 ? "" : "s");
		goto out;
	}
	if ((double)n > row->hi) {
		api_error_set(err, 422, (row->flags & API_P_HI_INVALID) ? "invalid_value" : "limit_exceeded", p->s, "%s holds at most %.0f items (got %zu)", p->s,
			      row->hi, n);
		goto out;
	}
	if (!(arr = json_array()))
		goto oom;
	api_param ir = row->type == API_P_LIST ? effective(&row->sub[0], c) : *row;
	for (size_t i = 0; i < n; i++) {
		size_t o2 = api_path_index(p, i);
		int r;
		if (row->type == API_P_LIST && ir.type == API_P_INT) {
			int k = 0;
			r = param_int_value(json_array_get(v, i), &ir, p->s, &k, err);
			item = r == 0 ? json_integer(k) : NULL;
			if (r == 0 && !item) {
				api_path_pop(p, o2);
				goto oom;
			}
		} else if (row->type == API_P_LIST) {
			double x = 0;
			r = api_param_value(json_array_get(v, i), &ir, p->s, &x, err);
			item = r == 0 ? ((ir.flags & API_P_RPM) ? json_real(x) : api_json_quantity(x)) : NULL;
			if (r == 0 && !item) {
				api_path_pop(p, o2);
				goto oom;
			}
		} else {
			r = read_object(row->sub, json_array_get(v, i), c, i, p, &item, NULL, err);
		}
		api_path_pop(p, o2);
		if (r != 0)
			goto out;
		if (json_array_append_new(arr, item) != 0) {
			item = NULL;
			goto oom;
		}
		item = NULL;
	}
	rc = 0;
	goto out;
oom:
	api_error_set(err, 500, "out_of_memory", p->s, "out of memory reading %s", p->s);
out:
	api_path_pop(p, old);
	if (rc == 0) {
		*canon = arr;
		arr = NULL;
	}
	json_decref(arr);
	return rc;
}

/* A UNIT row: a unit string of the row's dimension (lo: the least length; "" is the SI unit
 * when lo is 0); API_NDIM: any string, left to the row's check. */
static int read_unit(const api_param *row, const json_t *obj, api_path *p, json_t **cv, api_error *err)
{
	const json_t *v = row_value(obj, row);
	size_t old = api_path_key(p, row->key);
	double f;
	api_dim found;
	int rc = -1;
	if (!v) {
		rc = absent(row, p->s, err); /* absent and not required: left out */
		goto out;
	}
	if (!json_is_string(v) || json_string_length(v) > (size_t)row->hi ||
	    strlen(json_string_value(v)) != json_string_length(v)) {
		api_error_set(err, 422, "invalid_value", p->s, "%s must be a unit string (at most %.0f characters)",
			      p->s, row->hi);
		goto out;
	}
	const char *u = json_string_value(v);
	int lk = row->dim == API_NDIM || ((double)strlen(u) < 1 && row->lo <= 0) ? 0
		 : (double)strlen(u) < row->lo					    ? -1
										    : api_unit_lookup(u, row->dim, &f, &found);
	if (lk != 0) {
		api_error_set(err, 422, lk < 0 ? "unknown_unit" : "wrong_dimension", p->s,
			      "%s: \"%s\" is not a unit of %s (%s)", p->s, u, api_dim_name(row->dim),
			      api_dim_units(row->dim));
		goto out;
	}
	rc = (*cv = json_string(u)) ? 0 : -1;
out:
	api_path_pop(p, old);
	return rc;
}

/* An OPTIONAL row that is absent: its default into dst (at, may be NULL), nothing into
 * the canonical form. */
static void optional_default(const api_param *row, char *at)
{
	if (at && (row->type == API_P_QUANTITY || row->type == API_P_NUMBER)) {
		memcpy(at, &row->def, sizeof row->def);
	} else if (at && (row->type == API_P_INT || row->type == API_P_ENUM || row->type == API_P_BOOL)) {
		int i = (int)row->def;
		memcpy(at, &i, sizeof i);
	}
}

/* A QUANTITY or NUMBER row of obj into *cv (new reference) and at (may be NULL): "bit"
 * for a BIT row (NaN in dst), the inherited value for an absent INHERIT row, else the
 * checked quantity. Returns 0, or -1 with *err. */
static int read_number(const api_param *row, const json_t *obj, api_path *p, char *at, json_t **cv,
		       api_error *err)
{
	double x = 0;
	int present = 0;
	const json_t *v = row_value(obj, row);
	if ((row->flags & API_P_BIT) && ((!v && !(row->flags & API_P_REQUIRED)) ||
					 (json_is_string(v) && strcmp(json_string_value(v), "bit") == 0))) {
		x = NAN;
		*cv = json_string("bit");
	} else if ((row->flags & API_P_INHERIT) && at && !v) {
		memcpy(&x, at, sizeof x); /* the inherited value, kept */
		*cv = api_json_quantity(x);
	} else {
		if (api_param_quantity(obj, row, p, &x, &present, err) != 0)
			return -1;
		/* absent with NULL_DEFAULT: null in the canonical form, row->def in dst */
		*cv = !present && (row->flags & API_P_NULL_DEFAULT) ? json_null()
		      : (row->flags & API_P_RPM) ? json_real(x) /* rounded when converted */
						 : api_json_quantity(x);
	}
	if (at)
		memcpy(at, &x, sizeof x);
	return 0;
}

/* One scalar or nested row of c->in into *cv (new reference; NULL: left out) and c->dst. */
static int read_row(const api_param *row0, api_pctx *c, api_path *p, json_t **cv, api_error *err)
{
	api_param eff = effective(row0, c);
	const api_param *row = &eff;
	const json_t *obj = c->in;
	char *at = c->dst && row->offset >= 0 ? (char *)c->dst + row->offset : NULL;
	int present = 0, rc = -1;
	*cv = NULL;
	if ((row->flags & API_P_OPTIONAL) && !(row->flags & API_P_REQUIRED) && !row_value(obj, row) &&
	    row->type != API_P_OBJECT) {
		optional_default(row, at);
		return 0;
	}
	switch (row->type) {
	case API_P_QUANTITY:
	case API_P_NUMBER:
		rc = read_number(row, obj, p, at, cv, err);
		break;
	case API_P_INT:
	case API_P_ENUM: {
		int i = 0;
		if ((row->type == API_P_INT ? api_param_int(obj, row, p, &i, &present, err)
					    : api_param_enum(obj, row, p, &i, &present, err)) != 0)
			break;
		if (!present && (row->flags & API_P_NULL_DEFAULT))
			*cv = json_null();
		else
			*cv = row->type == API_P_INT ? json_integer(i) : json_string(row->words[i]);
		if (at)
			memcpy(at, &i, sizeof i);
		rc = 0;
		break;
	}
	case API_P_BOOL: {
		int b = 0;
		if (param_bool(obj, row, p, &b, err) != 0)
			break;
		/* absent with NULL_DEFAULT: null in the canonical form, row->def in dst */
		*cv = !row_value(obj, row) && (row->flags & API_P_NULL_DEFAULT) ? json_null()
									     : json_boolean(b);
		if (at)
			memcpy(at, &b, sizeof b);
		rc = 0;
		break;
	}
	case API_P_STRING: {
		const char *s = NULL;
		if (param_string(obj, row, p, &s, err) != 0)
			break;
		*cv = json_string(s);
		rc = 0;
		break;
	}
	case API_P_UNIT:
		if ((rc = read_unit(row, obj, p, cv, err)) == 0 && !*cv)
			return 0; /* absent, not required */
		break;
	case API_P_OBJECT: {
		const json_t *v = row_value(obj, row);
		size_t old = api_path_key(p, row->key);
		if (!v && (row->flags & API_P_REQUIRED))
			rc = absent(row, p->s, err);
		else if (!v && (row->flags & API_P_OPTIONAL))
			rc = 0; /* left out */
		else if (!v && (row->flags & API_P_NULL_DEFAULT))
			*cv = json_null(), rc = 0;
		else
			rc = read_object(row->sub, v, c, (size_t)-1, p, cv,
					 c->dst && row->offset >= 0 ? (char *)c->dst + row->offset : c->dst, err);
		api_path_pop(p, old);
		if (rc == 0 && !*cv && !v)
			return 0;
		break;
	}
	case API_P_ARRAY:
	case API_P_LIST:
		rc = read_array(row, c, p, cv, err);
		break;
	}
	if (rc == 0 && !*cv) {
		api_error_set(err, 500, "out_of_memory", p->s, "out of memory reading %s",
			      p->n ? p->s : "params");
		rc = -1;
	}
	if (rc == 0 && (row0->flags & API_P_NOT_WITH_MODEL) && c->model) {
		size_t old = api_path_key(p, row->key);
		api_error_set(err, 422, "invalid_value", p->s,
			      "%s: with a drillstring model this value comes from the model; leave it out",
			      p->s);
		api_path_pop(p, old);
		json_decref(*cv);
		*cv = NULL;
		rc = -1;
	}
	return rc;
}

/* Does a row of the table with this key apply in c? */
static int key_applies(const api_param *rows, const char *key, const api_pctx *c)
{
	for (const api_param *r = rows; r->key; r++)
		if (strcmp(r->key, key) == 0 && applies(r, c))
			return 1;
	return 0;
}

/* The object v by the rows, its reading enclosed in up (NULL at the top). */
static int read_object(const api_param *rows, const json_t *v, api_pctx *up, size_t index, api_path *p,
		       json_t **canon, void *dst, api_error *err)
{
	json_t *cv = NULL;
	api_pctx c = {up ? up->model : NULL, v, NULL, up, dst, index};
	const api_param *r;
	int rc = -1;
	*canon = NULL;
	if (v && api_params_check_keys(rows, v, p, err) != 0)
		goto out;
	if (!(c.canon = json_object()))
		goto oom;
	for (r = rows; r->key; r++) {
		const api_param_ext *x = ext_of(r);
		if (!applies(r, &c)) {
			if (v && json_object_get(v, r->key) && !key_applies(rows, r->key, &c)) {
				size_t old = api_path_key(p, r->key);
				api_error_set(err, 422, "unknown_field", p->s, "%s is not a field of this %s",
					      p->s, x->when_on);
				api_path_pop(p, old);
				goto out;
			}
			continue;
		}
		if (read_row(r, &c, p, &cv, err) != 0)
			goto out;
		if (cv && json_object_set_new(c.canon, r->key, cv) != 0) {
			cv = NULL;
			goto oom;
		}
		cv = NULL;
		if (x && x->check && x->check(r, &c, p, err) != 0)
			goto out;
	}
	if (ext_of(r) && ext_of(r)->check && ext_of(r)->check(r, &c, p, err) != 0)
		goto out;
	*canon = c.canon;
	c.canon = NULL;
	rc = 0;
	goto out;
oom:
	api_error_set(err, 500, "out_of_memory", p->s, "out of memory reading %s", p->n ? p->s : "params");
out:
	json_decref(c.canon);
	return rc;
}

int api_params_read_model(const api_param *rows, const api_model *model, const json_t *v, api_path *p,
			  json_t **canon, void *dst, api_error *err)
{
	api_pctx top = {model, NULL, NULL, NULL, dst, (size_t)-1};
	size_t n = p->n;
	int rc = read_object(rows, v, &top, (size_t)-1, p, canon, dst, err);
	api_path_pop(p, n);
	return rc;
}

int api_params_read(const api_param *rows, const json_t *v, api_path *p, json_t **canon, void *dst,
		    api_error *err)
{
	return api_params_read_model(rows, NULL, v, p, canon, dst, err);
}

void api_params_copy(const api_param *rows, const json_t *canon, void *dst)
{
	for (const api_param *r = rows; r->key; r++) {
		const json_t *v = json_object_get(canon, r->key);
		char *at = r->offset >= 0 ? (char *)dst + r->offset : NULL;
		if (r->type == API_P_OBJECT) {
			api_params_copy(r->sub, json_is_object(v) ? v : NULL, at ? at : dst);
			continue;
		}
		if (!at || (!v && ext_of(r) && ext_of(r)->when_on))
			continue; /* nowhere, or a variant row that does not apply */
		if (r->type == API_P_QUANTITY || r->type == API_P_NUMBER) {
			int bit = json_is_string(v) && strcmp(json_string_value(v), "bit") == 0;
			double x = json_is_number(v)   ? json_number_value(v)
				   : bit	       ? NAN
				   : json_is_string(v) ? INFINITY /* "rigid" */
						       : r->def;  /* null or absent */
			memcpy(at, &x, sizeof x);
		} else if (r->type == API_P_INT) {
			int i = json_is_integer(v) ? (int)json_integer_value(v) : (int)r->def;
			memcpy(at, &i, sizeof i);
		} else if (r->type == API_P_BOOL) {
			int b = json_is_boolean(v) ? json_is_true(v) : r->def != 0;
			memcpy(at, &b, sizeof b);
		} else if (r->type == API_P_ENUM) {
			int i = (int)r->def;
			const char *const *w = words_of(r);
			for (int k = 0; json_is_string(v) && w[k]; k++)
				if (strcmp(w[k], json_string_value(v)) == 0)
					i = k;
			memcpy(at, &i, sizeof i);
		}
	}
}

/* ---- JSON Schema ------------------------------------------------------------------- */

static json_t *schema_object(const api_param *rows);

static json_t *schema_types(const api_param *r, const char *a, const char *b)
{
	int nullable = (r->flags & (API_P_NULL_ABSENT | API_P_NULL_DEFAULT)) != 0;
	json_t *t = json_array();
	if (!b && !nullable) {
		json_decref(t);
		return json_string(a);
	}
	if (t) {
		json_array_append_new(t, json_string(a));
		if (b)
			json_array_append_new(t, json_string(b));
		if (nullable)
			json_array_append_new(t, json_string("null"));
	}
	return t;
}

/* The dimension annotations of a quantity or unit row: "x-dimension" and "x-unit" (the SI
 * unit a bare number means), or for a dimension that depends on another param,
 * "x-dimension-on" and "x-dimensions" {word: dimension} (x-dimension: the first word's). */
static int schema_dim(json_t *s, const api_param *r)
{
	const api_param_ext *x = ext_of(r);
	api_dim d = x && x->dim_on ? x->dims[0] : r->dim;
	int bad = 0;
	if (d != API_NDIM) {
		bad |= json_object_set_new(s, "x-dimension", json_string(api_dim_key(d)));
		bad |= json_object_set_new(s, "x-unit",
					   json_string((r->flags & API_P_RPM) ? "rev/min" : api_dim_si(d)));
	}
	if (x && x->dim_on) {
		json_t *m = json_object();
		for (int i = 0; m && x->dim_words[i] && i < API_P_MAX_WORDS; i++)
			if (x->dims[i] != API_NDIM)
				bad |= json_object_set_new(m, x->dim_words[i], json_string(api_dim_key(x->dims[i])));
		bad |= json_object_set_new(s, "x-dimension-on", json_string(x->dim_on));
		bad |= json_object_set_new(s, "x-dimensions", m);
	}
	return bad;
}

/* "x-when": {"on": key, "words": [...], "required": [...]} of a row that applies for some
 * words of another param only. */
static int schema_when(json_t *s, const api_param *rows, const api_param *r)
{
	const api_param_ext *x = ext_of(r);
	unsigned when = 0, req = 0;
	if (!x || !x->when_on)
		return 0;
	for (const api_param *q = rows; q->key; q++) /* every variant row of the key */
		if (strcmp(q->key, r->key) == 0 && ext_of(q) && ext_of(q)->when_on) {
			when |= ext_of(q)->when;
			req |= ext_of(q)->required_when;
		}
	json_t *w = json_array(), *rq = json_array();
	int bad = !w || !rq;
	for (int i = 0; !bad && x->on_words[i] && i < API_P_MAX_WORDS; i++) {
		if ((when >> i) & 1u)
			bad |= json_array_append_new(w, json_string(x->on_words[i]));
		if ((req >> i) & 1u)
			bad |= json_array_append_new(rq, json_string(x->on_words[i]));
	}
	bad |= json_object_set_new(s, "x-when", json_pack("{s:s,s:O,s:O}", "on", x->when_on, "words", w,
							   "required", rq));
	json_decref(w);
	json_decref(rq);
	return bad;
}

/* One row's schema; new reference or NULL. */
static json_t *schema_row(const api_param *r)
{
	json_t *s = json_object();
	int bad = !s, req = (r->flags & API_P_REQUIRED) != 0, nulldef = (r->flags & API_P_NULL_DEFAULT) != 0;
	int nodef = req || (r->flags & (API_P_OPTIONAL | API_P_NOT_WITH_MODEL)) ||
		    (ext_of(r) && ext_of(r)->required_when);
	const char *lo_key = (r->flags & API_P_LO_OPEN) ? "exclusiveMinimum" : "minimum";
	int lo = !(r->flags & API_P_NO_LO);
	switch (r->type) {
	case API_P_QUANTITY:
	case API_P_NUMBER:
		if (r->type == API_P_QUANTITY) {
			bad |= json_object_set_new(s, "type", schema_types(r, "number", "string"));
			bad |= schema_dim(s, r);
		} else {
			bad |= json_object_set_new(s, "type", schema_types(r, "number", NULL));
		}
		if (lo)
			bad |= json_object_set_new(s, lo_key, json_real(r->lo));
		if (r->flags & API_P_HI_LENGTH)
			bad |= json_object_set_new(s, "x-maximum", json_string("the model's string length"));
		else if (isfinite(r->hi))
			bad |= json_object_set_new(s, "maximum", json_real(r->hi));
		if (r->flags & API_P_BIT)
			bad |= json_object_set_new(s, "default", json_string("bit"));
		else if (!nodef)
			bad |= json_object_set_new(s, "default", nulldef ? json_null() : json_real(r->def));
		break;
	case API_P_INT:
		bad |= json_object_set_new(s, "type", schema_types(r, "integer", NULL));
		bad |= json_object_set_new(s, "minimum", json_integer((json_int_t)r->lo));
		bad |= json_object_set_new(s, "maximum", json_integer((json_int_t)r->hi));
		if (!nodef)
			bad |= json_object_set_new(s, "default",
						   nulldef ? json_null() : json_integer((json_int_t)r->def));
		break;
	case API_P_ENUM: {
		const char *const *w = words_of(r);
		json_t *e = json_array();
		for (int i = 0; e && w[i]; i++)
			bad |= json_array_append_new(e, json_string(w[i]));
		if (e && (nulldef || (r->flags & API_P_NULL_ABSENT))) /* the canonical form may say null */
			bad |= json_array_append_new(e, json_null());
		bad |= json_object_set_new(s, "enum", e);
		if (!nodef)
			bad |= json_object_set_new(s, "default",
						   nulldef ? json_null() : json_string(w[(int)r->def]));
		break;
	}
	case API_P_BOOL:
		bad |= json_object_set_new(s, "type", schema_types(r, "boolean", NULL));
		if (!nodef)
			bad |= json_object_set_new(s, "default", json_boolean(r->def != 0));
		break;
	case API_P_STRING:
	case API_P_UNIT:
		bad |= json_object_set_new(s, "type", json_string("string"));
		bad |= json_object_set_new(s, "maxLength", json_integer((json_int_t)r->hi));
		if (r->type == API_P_UNIT)
			bad |= schema_dim(s, r);
		break;
	case API_P_OBJECT:
		json_decref(s);
		s = schema_object(r->sub);
		bad = !s;
		if (!bad && (r->flags & (API_P_NULL_ABSENT | API_P_NULL_DEFAULT)))
			bad |= json_object_set_new(s, "type", json_pack("[s,s]", "object", "null"));
		break;
	case API_P_ARRAY:
	case API_P_LIST:
		bad |= json_object_set_new(s, "type", schema_types(r, "array", NULL));
		bad |= json_object_set_new(s, "minItems", json_integer((json_int_t)r->lo));
		bad |= json_object_set_new(s, "maxItems", json_integer((json_int_t)r->hi));
		bad |= json_object_set_new(s, "items",
					   r->type == API_P_LIST ? schema_row(&r->sub[0]) : schema_object(r->sub));
		break;
	}
	if (!bad && r->doc)
		bad |= json_object_set_new(s, "description", json_string(r->doc));
	if (bad) {
		json_decref(s);
		s = NULL;
	}
	return s;
}

static json_t *schema_object(const api_param *rows)
{
	json_t *s = json_object(), *props = json_object(), *req = json_array();
	int bad = !s || !props || !req;
	for (const api_param *r = rows; !bad && r->key; r++) {
		json_t *rs, *first = json_object_get(props, r->key);
		bad |= !(rs = schema_row(r)) || schema_when(rs, rows, r);
		if (rs && (r->flags & API_P_NOT_WITH_MODEL))
			bad |= json_object_set_new(rs, "x-required-without-model", json_boolean(r->flags & API_P_REQUIRED));
		if (first && !bad) {
			/* a second variant of the key (x-when says for which words): the value must
			 * fit one of them, e.g. a pulse's duration > 0 or another type's >= 0 */
			json_t *any = json_object_get(first, "anyOf");
			if (any)
				bad |= json_array_append_new(any, rs);
			else
				bad |= json_object_set_new(props, r->key, json_pack("{s:[O,o]}", "anyOf", first, rs)) != 0;
			continue;
		}
		bad |= json_object_set_new(props, r->key, rs);
		if ((r->flags & API_P_REQUIRED) && !(r->flags & API_P_NOT_WITH_MODEL)) /* with a model: absent */
			bad |= json_array_append_new(req, json_string(r->key));
	}
	if (!bad) {
		bad |= json_object_set_new(s, "type", json_string("object"));
		bad |= json_object_set_new(s, "additionalProperties", json_false());
		if (json_array_size(req))
			bad |= json_object_set(s, "required", req);
		bad |= json_object_set(s, "properties", props);
	}
	json_decref(props);
	json_decref(req);
	if (bad) {
		json_decref(s);
		s = NULL;
	}
	return s;
}

json_t *api_params_schema(const api_param *rows)
{
	json_t *body = schema_object(rows);
	json_t *s =
	    body ? json_pack("{s:s}", "$schema", "https://json-schema.org/draft/2020-12/schema") : NULL;
	if (!s || json_object_update(s, body) != 0) {
		json_decref(s);
		s = NULL;
	}
	json_decref(body);
	return s;
}
