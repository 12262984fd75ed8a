/* tests/api/test_validate.c: api_job_prepare on the data-driven cases of tests/api/cases
 * (each {"request" | "request_text", "expect": {"ok"} | {"status","code","path"?,
 * "message_contains"?}}), plus the limits that need big generated requests, the kinds
 * document and its examples, the thesis cases and the error body. */
#include <dirent.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "api_int.h"
#include "check.h"

static char *cases_dir(void)
{
	static char dir[512];
	const char *env = getenv("API_CASES");
	if (env) {
		snprintf(dir, sizeof dir, "%s", env);
		return dir;
	}
	/* __FILE__ is tests/api/test_validate.c relative to the tree the build ran in */
	snprintf(dir, sizeof dir, "%s", __FILE__);
	char *slash = strrchr(dir, '/');
	if (slash)
		snprintf(slash, sizeof dir - (size_t)(slash - dir), "/cases");
	else
		snprintf(dir, sizeof dir, "cases");
	return dir;
}

static int cmp(const void *a, const void *b)
{
	return strcmp(*(char *const *)a, *(char *const *)b);
}

/* Runs one case file; returns 0 when it ran (pass or fail reported), -1 when unreadable. */
static int run_case(const char *dir, const char *name)
{
	char path[1024];
	json_error_t je;
	snprintf(path, sizeof path, "%s/%s", dir, name);
	json_t *c = json_load_file(path, 0, &je);
	if (!c) {
		CHECK(0, "%s: case file is valid JSON: %s", name, je.text);
		return -1;
	}
	const json_t *req = json_object_get(c, "request"), *text = json_object_get(c, "request_text");
	const json_t *ex = json_object_get(c, "expect");
	char *body =
	    text ? strdup(json_string_value(text)) : json_dumps(req, JSON_PRESERVE_ORDER | JSON_COMPACT);
	api_job_spec spec;
	api_error err;
	memset(&err, 0, sizeof err);
	int rc = api_job_prepare(body, strlen(body), &spec, &err);
	if (json_is_true(json_object_get(ex, "ok"))) {
		CHECK(rc == 0 && spec.canonical && strlen(spec.cache_key) == 64,
		      "%s: accepted (got %d %s at \"%s\": %s)", name, err.http_status, err.code, err.path,
		      err.message);
	} else {
		int want_status = (int)json_integer_value(json_object_get(ex, "status"));
		const char *want_code = json_string_value(json_object_get(ex, "code"));
		const char *want_path = json_string_value(json_object_get(ex, "path"));
		const char *contains = json_string_value(json_object_get(ex, "message_contains"));
		int ok = rc == -1 && err.http_status == want_status && want_code &&
			 strcmp(err.code, want_code) == 0 &&
			 (!want_path || strcmp(err.path, want_path) == 0) &&
			 (!contains || strstr(err.message, contains)) && !spec.canonical;
		CHECK(ok, "%s: %d %s at \"%s\" (got %d %s at \"%s\": %s)", name, want_status,
		      want_code ? want_code : "?", want_path ? want_path : "*", err.http_status, err.code,
		      err.path, err.message);
	}
	api_job_spec_free(&spec);
	free(body);
	json_decref(c);
	return 0;
}

/* A request with n sections of 1 m and m sensors. */
static char *big_request(int n, int m)
{
	json_t *secs = json_array(), *comps = json_array();
	for (int i = 0; i < n; i++)
		json_array_append_new(secs, json_pack("{s:f,s:s}", "length", 1.0, "outer_diameter", "5 in"));
	for (int i = 0; i < m; i++)
		json_array_append_new(comps, json_pack("{s:s,s:f}", "type", "sensor", "at", 0.5));
	json_t *r = json_pack("{s:s,s:{s:o,s:o,s:{s:s}}}", "kind", "modal.axial", "model", "sections", secs,
			      "components", comps, "bit", "axial", "fixed");
	char *s = json_dumps(r, JSON_COMPACT);
	json_decref(r);
	return s;
}

static void expect(const char *body, int status, const char *code, const char *path, const char *name)
{
	api_job_spec spec;
	api_error err;
	memset(&err, 0, sizeof err);
	int rc = api_job_prepare(body, strlen(body), &spec, &err);
	CHECK(status == 0 ? rc == 0
			  : (rc == -1 && err.http_status == status && strcmp(err.code, code) == 0 &&
			     strcmp(err.path, path) == 0),
	      "%s: %d %s at %s (got %d %s at \"%s\": %s)", name, status, code ? code : "ok", path ? path : "",
	      err.http_status, err.code, err.path, err.message);
	api_job_spec_free(&spec);
}

/* Threads preparing the same request and reading the kinds document at once: the api has
 * no mutable global state but the pthread_once documents. */
static const char thread_body[] =
    "{\"kind\":\"modal.axial\",\"model\":{\"sections\":[{\"length\":\"123.4 m\","
    "\"outer_diameter\":\"6.5 in\",\"inner_diameter\":\"2.8 in\"}],\"bit\":{\"axial\":\"fixed\"}}}";

static void *prepare_loop(void *arg)
{
	char *key = arg;
	for (int i = 0; i < 200; i++) {
		api_job_spec spec;
		api_error err;
		if (api_job_prepare(thread_body, sizeof thread_body - 1, &spec, &err) != 0 ||
		    !api_kinds_json()[0]) {
			key[0] = '!';
			break;
		}
		if (i == 0)
			memcpy(key, spec.cache_key, 65);
		else if (strcmp(key, spec.cache_key) != 0)
			key[0] = '!';
		api_job_spec_free(&spec);
	}
	return NULL;
}

int main(void)
{
	const char *dir = cases_dir();
	DIR *d = opendir(dir);
	char *names[512];
	int n = 0;
	CHECK(d != NULL, "cases folder %s opens", dir);
	for (struct dirent *e; d && (e = readdir(d)) && n < 512;)
		if (strlen(e->d_name) > 5 && strcmp(e->d_name + strlen(e->d_name) - 5, ".json") == 0)
			names[n++] = strdup(e->d_name);
	if (d)
		closedir(d);
	qsort(names, (size_t)n, sizeof names[0], cmp);
	CHECK(n >= 90, "at least 90 case files (found %d)", n);
	for (int i = 0; i < n; i++) {
		run_case(dir, names[i]);
		free(names[i]);
	}

	/* array limits: exactly at the limit accepted, one past refused */
	char *b = big_request(API_MAX_SECTIONS, 0);
	expect(b, 0, NULL, NULL, "2000 sections accepted");
	free(b);
	b = big_request(API_MAX_SECTIONS + 1, 0);
	expect(b, 422, "limit_exceeded", "model.sections", "2001 sections refused");
	free(b);
	b = big_request(1, API_MAX_COMPONENTS);
	expect(b, 0, NULL, NULL, "2000 components accepted");
	free(b);
	b = big_request(1, API_MAX_COMPONENTS + 1);
	expect(b, 422, "limit_exceeded", "model.components", "2001 components refused");
	free(b);
	/* body size and a NUL inside the bytes */
	{
		size_t len = API_MAX_BODY_BYTES + 1;
		char *big = malloc(len);
		memset(big, ' ', len);
		api_job_spec spec;
		api_error err;
		CHECK(api_job_prepare(big, len, &spec, &err) == -1 && err.http_status == 413,
		      "a body over %u bytes: 413 (got %d)", API_MAX_BODY_BYTES, err.http_status);
		free(big);
		static const char nul[] = "{\"kind\":\"modal.axial\"}\0garbage";
		CHECK(api_job_prepare(nul, sizeof nul - 1, &spec, &err) == -1 && err.http_status == 400,
		      "bytes after a NUL: 400 (got %d %s)", err.http_status, err.code);
		/* nesting exactly at the cap is not refused for depth */
		char deep[256];
		snprintf(deep, sizeof deep, "{\"kind\":\"modal.axial\",\"params\":{\"x\":%.*s%.*s}}",
			 API_MAX_JSON_DEPTH - 2, "[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[",
			 API_MAX_JSON_DEPTH - 2, "]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]");
		CHECK(api_job_prepare(deep, strlen(deep), &spec, &err) == -1 &&
			  strcmp(err.code, "limit_exceeded") != 0,
		      "nesting of exactly %d levels passes the depth cap (then: %s)", API_MAX_JSON_DEPTH,
		      err.code);
	}

	/* hostile keys: a 300-byte unknown key and a multi-byte one; the path is truncated,
	 * never overrun, and the error body stays valid JSON */
	{
		char body[1024], key[301];
		memset(key, 'k', 300);
		key[300] = '\0';
		for (int i = 250; i + 2 <= 300; i += 2)
			memcpy(key + i, "\xc3\xa9", 2);
		snprintf(body, sizeof body,
			 "{\"kind\":\"modal.axial\",\"model\":{\"sections\":"
			 "[{\"length\":1,\"outer_diameter\":0.1,\"%s\":1}]}}",
			 key);
		api_job_spec spec;
		api_error err;
		int rc = api_job_prepare(body, strlen(body), &spec, &err);
		char *ej = rc ? api_error_json(&err) : NULL;
		json_t *j = ej ? json_loads(ej, 0, NULL) : NULL;
		CHECK(rc == -1 && strcmp(err.code, "unknown_field") == 0 &&
			  strncmp(err.path, "model.sections[0].kkkk", 22) == 0 && j,
		      "a 300-byte unknown key: unknown_field, path truncated, valid error JSON");
		free(ej);
		json_decref(j);
	}
	{
		pthread_t t[3];
		char keys[3][65];
		for (int i = 0; i < 3; i++)
			pthread_create(&t[i], NULL, prepare_loop, keys[i]);
		for (int i = 0; i < 3; i++)
			pthread_join(t[i], NULL);
		CHECK(keys[0][0] != '!' && strcmp(keys[0], keys[1]) == 0 && strcmp(keys[1], keys[2]) == 0,
		      "3 threads x 200 prepares: one key, no failure");
	}

	/* the kinds document parses; every example is accepted and names its kind */
	{
		json_t *doc = json_loads(api_kinds_json(), JSON_REJECT_DUPLICATES, NULL);
		json_t *kinds = json_object_get(doc, "kinds"), *k;
		size_t i;
		CHECK(json_array_size(kinds) >= 2, "api_kinds_json lists the kinds (%zu)",
		      json_array_size(kinds));
		CHECK(api_kinds_json() == api_kinds_json(), "api_kinds_json is built once");
		json_array_foreach(kinds, i, k)
		{
			const char *name = json_string_value(json_object_get(k, "kind"));
			json_t *ex = json_object_get(k, "example");
			json_t *schema = json_object_get(k, "params_schema");
			char *body = json_dumps(ex, JSON_COMPACT);
			api_job_spec spec;
			api_error err;
			int rc = body ? api_job_prepare(body, strlen(body), &spec, &err) : -1;
			CHECK(name && json_is_object(schema) &&
				  json_is_string(json_object_get(k, "summary")) && rc == 0 &&
				  strcmp(spec.kind, name) == 0,
			      "kind %s: summary, schema, and its example is accepted (%s)", name ? name : "?",
			      rc == 0 ? "ok" : err.message);
			if (rc == 0) {
				/* api_job_run re-reads the canonical request with the same parser:
				 * it must be accepted and give itself back */
				api_job_spec again;
				int rc2 =
				    api_job_prepare(spec.canonical, strlen(spec.canonical), &again, &err);
				CHECK(rc2 == 0 && strcmp(again.canonical, spec.canonical) == 0 &&
					  strcmp(again.cache_key, spec.cache_key) == 0,
				      "kind %s: the canonical form of its example is a fixed point (%s)",
				      name ? name : "?", rc2 ? err.message : "ok");
				if (rc2 == 0)
					api_job_spec_free(&again);
				api_job_spec_free(&spec);
			}
			free(body);
		}
		json_decref(doc);
	}

	/* the thesis cases' requests (tests/cases) are accepted */
	{
		const char *cd = getenv("DRILLDYN_CASES");
		const char *files[] = {"axial-string-table-3-1.json", "torsional-string-table-3-1.json"};
		for (int i = 0; i < 2; i++) {
			char path[1024];
			snprintf(path, sizeof path, "%s/%s", cd ? cd : DRILLDYN_TEST_CASES, files[i]);
			json_t *c = json_load_file(path, 0, NULL);
			char *body = c ? json_dumps(json_object_get(c, "request"), JSON_COMPACT) : NULL;
			api_job_spec spec;
			api_error err;
			int rc = body ? api_job_prepare(body, strlen(body), &spec, &err) : -1;
			CHECK(rc == 0, "thesis case %s is accepted (%s)", files[i],
			      !c   ? "file not found; set DRILLDYN_CASES"
			      : rc ? err.message
				   : "ok");
			if (rc == 0)
				api_job_spec_free(&spec);
			free(body);
			json_decref(c);
		}
	}

	/* the error body */
	{
		api_error e;
		api_error_set(&e, 422, "invalid_value", "model.sections[2].inner_diameter",
			      "%s must be smaller than \"outer\"\n(%s)", "x", "6 in");
		char *s = api_error_json(&e);
		json_t *j = json_loads(s, 0, NULL);
		CHECK(j &&
			  strcmp(json_string_value(json_object_get(json_object_get(j, "error"), "path")),
				 "model.sections[2].inner_diameter") == 0 &&
			  strcmp(json_string_value(json_object_get(json_object_get(j, "error"), "message")),
				 "x must be smaller than \"outer\"\n(6 in)") == 0,
		      "api_error_json escapes and round-trips: %s", s);
		free(s);
		json_decref(j);
		api_error_set(&e, 400, "invalid_json", "", "bad");
		s = api_error_json(&e);
		j = json_loads(s, 0, NULL);
		CHECK(j && !json_object_get(json_object_get(j, "error"), "path"),
		      "no path when the whole request is at fault: %s", s);
		free(s);
		json_decref(j);
		/* a message cut inside a multi-byte character still makes valid JSON */
		char msg[600];
		memset(msg, 'a', sizeof msg);
		for (size_t i = 509; i + 2 < sizeof msg; i += 2)
			memcpy(msg + i, "\xc3\xa9", 2);
		msg[sizeof msg - 1] = '\0';
		api_error_set(&e, 422, "invalid_value", "", "%s", msg);
		s = api_error_json(&e);
		j = json_loads(s, 0, NULL);
		CHECK(j != NULL, "a truncated UTF-8 message still gives valid JSON");
		free(s);
		json_decref(j);
	}
	return check_done();
}
