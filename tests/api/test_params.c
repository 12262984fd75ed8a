/* tests/api/test_params.c: the parameter rows of api/params.h on a toy table (defaults,
 * bounds, unknown keys, units, enums, nested objects and arrays, copy into a struct), the
 * JSON Schema generated for every kind, and the canonical round trip of every example. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api_int.h"
#include "check.h"
#include "params.h"

typedef struct {
	double length, stiffness, band, ratio, inner;
	int count, mode, inner_n;
} toy;

static const char *const MODES[] = {"free", "fixed", "pinned", NULL};

static const api_param toy_inner[] = {
    {"depth", API_P_QUANTITY, API_DIM_LENGTH, 0, 0, 100, 2.5, NULL, NULL, API_P_AT(toy, inner), "depth"},
    {"n", API_P_INT, API_DIM_NONE, 0, 1, 9, 3, NULL, NULL, API_P_AT(toy, inner_n), NULL},
    API_PARAM_END};

static const api_param toy_item[] = {
    {"radius", API_P_QUANTITY, API_DIM_LENGTH, API_P_REQUIRED, 0, 1, 0, NULL, NULL, API_P_NOWHERE, NULL},
    API_PARAM_END};

static const api_param toy_rows[] = {
    {"length", API_P_QUANTITY, API_DIM_LENGTH, API_P_REQUIRED | API_P_LO_OPEN, 0, 1000, 0, NULL, NULL,
     API_P_AT(toy, length), "a length"},
    {"stiffness", API_P_QUANTITY, API_DIM_STIFFNESS, API_P_RIGID, 0, 1e9, 5e6, NULL, NULL,
     API_P_AT(toy, stiffness), NULL},
    {"band", API_P_QUANTITY, API_DIM_FREQUENCY, API_P_NULL_DEFAULT | API_P_LO_OPEN, 0, 100, 0, NULL, NULL,
     API_P_AT(toy, band), NULL},
    {"ratio", API_P_NUMBER, API_DIM_NONE, API_P_HI_INVALID | API_P_NULL_ABSENT, 0, 0.5, 0.3, NULL, NULL,
     API_P_AT(toy, ratio), NULL},
    {"count", API_P_INT, API_DIM_NONE, 0, 1, 50, 7, NULL, NULL, API_P_AT(toy, count), NULL},
    {"mode", API_P_ENUM, API_DIM_NONE, 0, 0, 0, 1, MODES, NULL, API_P_AT(toy, mode), NULL},
    {"name", API_P_STRING, API_DIM_NONE, 0, 0, 8, 0, NULL, NULL, API_P_NOWHERE, NULL},
    {"inner", API_P_OBJECT, API_DIM_NONE, 0, 0, 0, 0, NULL, toy_inner, API_P_NOWHERE, NULL},
    {"items", API_P_ARRAY, API_DIM_NONE, API_P_NULL_DEFAULT, 1, 3, 0, NULL, toy_item, API_P_NOWHERE, NULL},
    API_PARAM_END};

/* Reads text by rows into dst (n bytes, zeroed first): 0 with *canon, or -1 with err. */
static int rows_read(const api_param *rows, const char *text, json_t **canon, void *dst, size_t n,
		     api_error *err)
{
	json_t *v = json_loads(text, 0, NULL);
	api_path p;
	api_path_init(&p, "params");
	memset(dst, 0, n);
	memset(err, 0, sizeof *err);
	int rc = v ? api_params_read(rows, v, &p, canon, dst, err) : -2;
	json_decref(v);
	return rc;
}

/* Reads text by the toy rows: 0 with *canon and *t, or -1 with err. */
static int toy_read(const char *text, json_t **canon, toy *t, api_error *err)
{
	return rows_read(toy_rows, text, canon, t, sizeof *t, err);
}

/* The request must be refused with code at path. */
static void expect_error(const char *text, const char *code, const char *path, const char *name)
{
	json_t *c = NULL;
	toy t;
	api_error err;
	memset(&err, 0, sizeof err);
	int rc = toy_read(text, &c, &t, &err);
	CHECK(rc == -1 && !c && err.http_status == 422 && strcmp(err.code, code) == 0 &&
		  strcmp(err.path, path) == 0,
	      "%s: %s at %s (got %d %s at %s: %s)", name, code, path, rc, err.code, err.path, err.message);
	json_decref(c);
}

static void test_rows(void)
{
	json_t *c = NULL;
	toy t;
	api_error err;

	/* defaults: every row filled, null where the row has none */
	int rc = toy_read("{\"length\": \"12 in\"}", &c, &t, &err);
	char *s = c ? api_canonical_dump(c) : NULL;
	CHECK(rc == 0 && s &&
		  strcmp(s, "{\"band\":null,\"count\":7,\"inner\":{\"depth\":2.5,\"n\":3},\"items\":null,"
			    "\"length\":0.30480000000000002,\"mode\":\"fixed\",\"name\":\"\",\"ratio\":0."
			    "29999999999999999,"
			    "\"stiffness\":5000000.0}") == 0,
	      "defaults filled, units converted, keys sorted (%s)", s ? s : err.message);
	CHECK(rc == 0 && t.length == 0.3048 && t.stiffness == 5e6 && t.band == 0 && t.ratio == 0.3 &&
		  t.count == 7 && t.mode == 1 && t.inner == 2.5 && t.inner_n == 3,
	      "the engine struct gets every value (band absent: its def 0)");
	/* the copy from the canonical form gives the same struct */
	toy t2;
	memset(&t2, 0, sizeof t2);
	if (c)
		api_params_copy(toy_rows, c, &t2);
	CHECK(memcmp(&t, &t2, sizeof t) == 0, "api_params_copy of the canonical form: the same struct");
	/* the canonical form reads back to itself */
	json_t *again = NULL;
	api_path p;
	api_path_init(&p, "params");
	toy t3;
	rc = c ? api_params_read(toy_rows, c, &p, &again, &t3, &err) : -1;
	CHECK(rc == 0 && json_equal(c, again), "the canonical form is a fixed point of the rows");
	json_decref(again);
	json_decref(c);
	free(s);
	c = NULL;

	/* values given: units, rigid, enum, nested, array */
	rc = toy_read(
	    "{\"length\": \"3 ft\", \"stiffness\": \"rigid\", \"band\": \"600 rpm\", \"ratio\": 0.25,"
	    " \"count\": 50, \"mode\": \"pinned\", \"name\": \"bha\", \"inner\": {\"depth\": \"10 cm\"},"
	    " \"items\": [{\"radius\": \"4 in\"}, {\"radius\": 0.05}]}",
	    &c, &t, &err);
	CHECK(rc == 0 && fabs(t.length - 0.9144) < 1e-15 && isinf(t.stiffness) && t.band == 10.0 &&
		  t.count == 50 && t.mode == 2 && t.inner == 0.1 && t.inner_n == 3,
	      "given values: 3 ft, rigid, 600 rpm = 10 Hz, 50, pinned, 10 cm (%s)", rc ? err.message : "ok");
	CHECK(rc == 0 && json_is_string(json_object_get(c, "stiffness")) &&
		  json_array_size(json_object_get(c, "items")) == 2 &&
		  json_number_value(
		      json_object_get(json_array_get(json_object_get(c, "items"), 0), "radius")) == 0.1016,
	      "canonical: \"rigid\", the array of items in SI");
	toy t4;
	memset(&t4, 0, sizeof t4);
	if (c)
		api_params_copy(toy_rows, c, &t4);
	CHECK(memcmp(&t, &t4, sizeof t) == 0, "api_params_copy: rigid is +inf, the enum its index");
	json_decref(c);
	c = NULL;

	/* errors: codes and paths */
	expect_error("{}", "missing_field", "params.length", "a required quantity absent");
	expect_error("{\"length\": null}", "invalid_value", "params.length", "null where null is not absent");
	expect_error("{\"length\": 0}", "invalid_value", "params.length", "lo excluded (LO_OPEN)");
	expect_error("{\"length\": \"2 km\"}", "limit_exceeded", "params.length", "past the cap");
	expect_error("{\"length\": \"5 kg\"}", "wrong_dimension", "params.length", "a mass for a length");
	expect_error("{\"length\": \"5 furlong\"}", "unknown_unit", "params.length", "an unknown unit");
	expect_error("{\"length\": 1, \"ratio\": 0.6}", "invalid_value", "params.ratio",
		     "past a bound of physics (HI_INVALID)");
	expect_error("{\"length\": 1, \"ratio\": \"0.2\"}", "invalid_value", "params.ratio",
		     "a NUMBER row takes no string");
	expect_error("{\"length\": 1, \"stiffness\": \"rigid\", \"band\": \"rigid\"}", "invalid_value",
		     "params.band", "rigid only where the row allows it");
	expect_error("{\"length\": 1, \"count\": 2.5}", "invalid_value", "params.count", "an integer row");
	expect_error("{\"length\": 1, \"count\": 51}", "limit_exceeded", "params.count",
		     "an integer past its cap");
	expect_error("{\"length\": 1, \"count\": 0}", "invalid_value", "params.count",
		     "an integer below its minimum");
	expect_error("{\"length\": 1, \"mode\": \"clamped\"}", "invalid_value", "params.mode",
		     "a word not in the enum");
	expect_error("{\"length\": 1, \"name\": \"much too long\"}", "limit_exceeded", "params.name",
		     "a long string");
	expect_error("{\"length\": 1, \"colour\": 1}", "unknown_field", "params.colour", "an unknown key");
	expect_error("{\"length\": 1, \"inner\": {\"deep\": 1}}", "unknown_field", "params.inner.deep",
		     "an unknown key in a nested object");
	expect_error("{\"length\": 1, \"inner\": {\"depth\": \"-1 m\"}}", "invalid_value",
		     "params.inner.depth", "a nested value below its bound");
	expect_error("{\"length\": 1, \"inner\": 3}", "invalid_value", "params.inner",
		     "a nested object that is not one");
	expect_error("{\"length\": 1, \"items\": []}", "invalid_value", "params.items",
		     "an array below its minimum");
	expect_error("{\"length\": 1, \"items\": [{}, {}, {}, {}]}", "limit_exceeded", "params.items",
		     "an array past its cap");
	expect_error("{\"length\": 1, \"items\": [{\"radius\": 0.1}, {}]}", "missing_field",
		     "params.items[1].radius", "a required key of an array item");
	expect_error("{\"length\": 1, \"items\": [{\"radius\": 0.1, \"x\": 1}]}", "unknown_field",
		     "params.items[0].x", "an unknown key of an array item");

	/* the single quantity reader on its own */
	double x = 0;
	int present = 1;
	api_path_init(&p, "params");
	rc = api_get_quantity(NULL, "absent", API_DIM_TIME, 0, 0, 10, 4.25, &p, &x, &present, &err);
	CHECK(rc == 0 && x == 4.25 && present == 0 && strcmp(p.s, "params") == 0,
	      "api_get_quantity: absent gives the default, the path is restored");
	json_t *o = json_pack("{s:s}", "t", "250 ms");
	rc = api_get_quantity(o, "t", API_DIM_TIME, API_P_REQUIRED, 0, 10, 0, &p, &x, &present, &err);
	CHECK(rc == 0 && x == 0.25 && present == 1, "api_get_quantity: 250 ms = 0.25 s");
	json_decref(o);
}

/* Does the schema's "type" (a string or an array of them) allow t? */
static int type_has(const json_t *s, const char *t)
{
	const json_t *ty = json_object_get(s, "type");
	if (json_is_string(ty))
		return strcmp(json_string_value(ty), t) == 0;
	for (size_t i = 0; i < json_array_size(ty); i++)
		if (strcmp(json_string_value(json_array_get(ty, i)) ?: "", t) == 0)
			return 1;
	return 0;
}

static int schema_faults(const json_t *s, const char *where);

/* The faults of one property's schema prop at w (see schema_faults). */
static int prop_faults(const json_t *prop, const char *w)
{
	int bad = 0;
	const json_t *type = json_object_get(prop, "type"), *en = json_object_get(prop, "enum");
	if (!type && !json_is_array(en)) {
		printf("# %s: no type and no enum\n", w);
		return 1;
	}
	const json_t *lo =
	    json_object_get(prop, "minimum") ?: json_object_get(prop, "exclusiveMinimum");
	const json_t *hi = json_object_get(prop, "maximum"), *def = json_object_get(prop, "default");
	if (lo && hi && !(json_number_value(lo) <= json_number_value(hi))) {
		printf("# %s: minimum past maximum\n", w);
		bad++;
	}
	if (json_is_number(def) && ((lo && json_number_value(def) < json_number_value(lo)) ||
				    (hi && json_number_value(def) > json_number_value(hi)))) {
		printf("# %s: default outside the bounds\n", w);
		bad++;
	}
	if (json_is_string(def) && json_is_array(en)) {
		int found = 0;
		for (size_t i = 0; i < json_array_size(en); i++)
			found |= json_equal(json_array_get(en, i), def);
		if (!found) {
			printf("# %s: default not in the enum\n", w);
			bad++;
		}
	}
	if (type_has(prop, "object"))
		bad += schema_faults(prop, w);
	if (type_has(prop, "array") && type_has(json_object_get(prop, "items"), "object"))
		bad += schema_faults(json_object_get(prop, "items"), w);
	return bad;
}

/* Every property of an object schema has a type or an enum; required names properties;
 * bounds are ordered; a default lies within them. Recursive. Returns the faults. */
static int schema_faults(const json_t *s, const char *where)
{
	int bad = 0;
	const char *key;
	json_t *prop;
	const json_t *props = json_object_get(s, "properties"), *req = json_object_get(s, "required");
	if (json_is_object(s) && type_has(s, "object") && !props &&
	    json_is_object(json_object_get(s, "additionalProperties")))
		return 0; /* an open map: {"role": "unit"} */
	if (!json_is_object(s) || !type_has(s, "object") ||
	    !json_is_false(json_object_get(s, "additionalProperties")) || !json_is_object(props)) {
		printf("# %s: neither a closed object schema nor a map\n", where);
		return 1;
	}
	for (size_t i = 0; i < json_array_size(req); i++)
		if (!json_object_get(props, json_string_value(json_array_get(req, i)) ?: "")) {
			printf("# %s: required %s is no property\n", where,
			       json_string_value(json_array_get(req, i)));
			bad++;
		}
	json_object_foreach((json_t *)props, key, prop)
	{
		char w[256];
		snprintf(w, sizeof w, "%s.%s", where, key);
		const json_t *any = json_object_get(prop, "anyOf");
		if (json_is_array(any)) /* variants of a key by another param's word: each checked */
			for (size_t i = 0; i < json_array_size(any); i++)
				bad += prop_faults(json_array_get(any, i), w);
		else
			bad += prop_faults(prop, w);
	}
	return bad;
}

static void test_kinds(void)
{
	/* the toy table's schema */
	json_t *s = api_params_schema(toy_rows);
	CHECK(s && schema_faults(s, "toy") == 0 &&
		  strcmp(json_string_value(json_object_get(s, "$schema")) ?: "",
			 "https://json-schema.org/draft/2020-12/schema") == 0,
	      "toy schema: a closed 2020-12 object schema");
	const json_t *len = json_object_get(json_object_get(s, "properties"), "length");
	CHECK(json_number_value(json_object_get(len, "exclusiveMinimum")) == 0 &&
		  json_number_value(json_object_get(len, "maximum")) == 1000 &&
		  strcmp(json_string_value(json_object_get(len, "x-dimension")) ?: "", "length") == 0 &&
		  strcmp(json_string_value(json_object_get(len, "x-unit")) ?: "", "m") == 0 &&
		  json_array_size(json_object_get(s, "required")) == 1,
	      "toy schema: bounds, dimension and unit of a quantity; one required key");
	const json_t *items = json_object_get(json_object_get(s, "properties"), "items");
	CHECK(json_integer_value(json_object_get(items, "maxItems")) == 3 &&
		  json_is_object(json_object_get(json_object_get(items, "items"), "properties")),
	      "toy schema: an array of objects with its item count");
	json_decref(s);

	/* every kind: schema shape, example round trip */
	json_t *doc = json_loads(api_kinds_json(), JSON_REJECT_DUPLICATES, NULL), *k;
	size_t i;
	int nrows = 0;
	json_array_foreach(json_object_get(doc, "kinds"), i, k)
	{
		const char *name = json_string_value(json_object_get(k, "kind"));
		const api_kind *row = api_kind_find(name ? name : "");
		int faults = schema_faults(json_object_get(k, "params_schema"), name ? name : "?");
		CHECK(row && faults == 0,
		      "%s: its params schema is a closed object schema (maps typed), bounds ordered", name);
		char *body = json_dumps(json_object_get(k, "example"), JSON_COMPACT);
		api_job_spec a, b;
		api_error err;
		int rc = body ? api_job_prepare(body, strlen(body), &a, &err) : -1;
		int rc2 = rc == 0 ? api_job_prepare(a.canonical, strlen(a.canonical), &b, &err) : -1;
		CHECK(rc == 0 && rc2 == 0 && strcmp(a.canonical, b.canonical) == 0,
		      "%s: the canonical form of its example re-validates to itself", name);
		if (rc == 0 && row && row->params) {
			/* a table kind: the rows read its canonical params back to themselves */
			json_t *canon = json_loads(a.canonical, 0, NULL), *again = NULL;
			api_path p;
			api_path_init(&p, "params");
			const json_t *cp = json_object_get(canon, "params"), *mv = json_object_get(canon, "model");
			api_model model;
			api_path mp;
			api_path_init(&mp, "model");
			int hasm = mv && json_is_object(mv) && api_model_parse(mv, &mp, &model, &err) == 0;
			int r3 = api_params_read_model(row->params, hasm ? &model : NULL, cp, &p, &again, NULL, &err);
			if (hasm)
				api_model_free(&model);
			/* every canonical value comes back; a key the rows add (what normalise
			 * folds into another, as whirl.kinematics' hole_radius) is null */
			int same = r3 == 0;
			const char *key;
			json_t *val;
			json_object_foreach(again, key, val)
			{
				const json_t *want = json_object_get(cp, key);
				same &= want ? json_equal(want, val) : json_is_null(val);
			}
			json_object_foreach((json_t *)cp, key, val) same &=
			    json_object_get(again, key) != NULL;
			CHECK(same, "%s: its rows read its canonical params back to the same values (%s)",
			      name, r3 ? err.message : "ok");
			nrows++;
			json_decref(again);
			json_decref(canon);
		}
		if (rc2 == 0)
			api_job_spec_free(&b);
		if (rc == 0)
			api_job_spec_free(&a);
		free(body);
	}
	CHECK(nrows >= 2, "%d kinds are read by parameter rows", nrows);
	json_decref(doc);
}

/* The rev/min row (a bare number is rev/min as written, a string a frequency converted), the
 * boolean row, and the enum word cap. */
typedef struct {
	double rpm;
	int on, mode;
} toy2;

static const api_param toy2_rows[] = {
    {"rpm", API_P_QUANTITY, API_DIM_FREQUENCY, API_P_RPM | API_P_HI_INVALID, 0, 3000, 0, NULL, NULL,
     API_P_AT(toy2, rpm), NULL},
    {"on", API_P_BOOL, API_DIM_NONE, 0, 0, 0, 1, NULL, NULL, API_P_AT(toy2, on), NULL},
    {"mode", API_P_ENUM, API_DIM_NONE, 0, 0, 0, 0, MODES, NULL, API_P_AT(toy2, mode), NULL},
    API_PARAM_END};

static int toy2_read(const char *text, json_t **canon, toy2 *t, api_error *err)
{
	return rows_read(toy2_rows, text, canon, t, sizeof *t, err);
}

static void test_rpm_bool(void)
{
	json_t *c = NULL;
	toy2 t, t2;
	api_error err;
	/* 120.123456789012345 has more digits than the canonical 12: a bare rev/min is kept */
	int rc = toy2_read("{\"rpm\": 120.123456789012345, \"on\": false}", &c, &t, &err);
	CHECK(rc == 0 && t.rpm == 120.123456789012345 && t.on == 0 &&
		  json_real_value(json_object_get(c, "rpm")) == 120.123456789012345 &&
		  json_is_false(json_object_get(c, "on")) &&
		  strcmp(json_string_value(json_object_get(c, "mode")), "free") == 0,
	      "a bare rpm is rev/min as written; a boolean row reads false; the enum default");
	memset(&t2, 0, sizeof t2);
	api_params_copy(toy2_rows, c, &t2);
	CHECK(memcmp(&t, &t2, sizeof t) == 0, "api_params_copy of rpm, boolean and enum rows");
	json_decref(c);
	c = NULL;
	/* 2 Hz = 120 rev/min exactly */
	rc = toy2_read("{\"rpm\": \"2 Hz\"}", &c, &t, &err);
	CHECK(rc == 0 && t.rpm == 120.0 && t.on == 1, "\"2 Hz\" is 120 rev/min; the boolean default true");
	json_decref(c);
	c = NULL;
	rc = toy2_read("{\"rpm\": \"300 rpm\"}", &c, &t, &err);
	CHECK(rc == 0 && t.rpm == 300.0, "\"300 rpm\" is 300 rev/min");
	json_decref(c);
	c = NULL;
	const struct {
		const char *text, *code, *path;
	} bad[] = {
	    {"{\"rpm\": 3001}", "invalid_value", "params.rpm"},
	    {"{\"rpm\": \"51 Hz\"}", "invalid_value", "params.rpm"},
	    {"{\"rpm\": -1}", "invalid_value", "params.rpm"},
	    {"{\"rpm\": \"5 kg\"}", "wrong_dimension", "params.rpm"},
	    {"{\"on\": 1}", "invalid_value", "params.on"},
	    {"{\"on\": null}", "invalid_value", "params.on"},
	    {"{\"mode\": \"a-string-longer-than-any-word-of-an-enum-row\"}", "limit_exceeded", "params.mode"},
	    {"{\"mode\": \"hinged\"}", "invalid_value", "params.mode"},
	};
	for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
		rc = toy2_read(bad[i].text, &c, &t, &err);
		CHECK(rc == -1 && !c && strcmp(err.code, bad[i].code) == 0 &&
			  strcmp(err.path, bad[i].path) == 0,
		      "%s: %s at %s (got %s at %s: %s)", bad[i].text, bad[i].code, bad[i].path, err.code,
		      err.path, err.message);
		json_decref(c);
		c = NULL;
	}
	rc = toy2_read("{\"rpm\": 6000}", &c, &t, &err);
	CHECK(rc == -1 && strstr(err.message, "6000 rev/min"),
	      "the message echoes a bare rpm in rev/min (%s)", err.message);
	json_t *s = api_params_schema(toy2_rows);
	json_t *props = json_object_get(s, "properties");
	CHECK(strcmp(json_string_value(json_object_get(json_object_get(props, "rpm"), "x-unit")),
		     "rev/min") == 0 &&
		  strcmp(json_string_value(json_object_get(json_object_get(props, "on"), "type")),
			 "boolean") == 0 &&
		  json_is_true(json_object_get(json_object_get(props, "on"), "default")),
	      "schema: rpm in rev/min, a boolean with its default");
	json_decref(s);
}

int main(void)
{
	test_rows();
	test_rpm_bool();
	test_kinds();
	return check_done();
}
