/* tests/api/canon_snapshot.c: what api_job_prepare makes of every kind's example, ~4000
 * mutations of them, every case of tests/api/cases and mutations of the accepted ones: the
 * canonical text and cache key, or the error's status, code and path (message after " | ").
 * tests/api/canon_snapshot.sh diffs two trees' outputs. */
#include <dirent.h>
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api.h"

#define SNAP_MAX_CASES 4096 /* tests/api/cases holds ~130 files */

/* 1 when accepted */
static int one(const char *name, const char *text)
{
	api_job_spec s;
	api_error e;
	int ok = api_job_prepare(text, strlen(text), &s, &e) == 0;
	if (ok) {
		printf("%s OK %s\n%s\n", name, s.cache_key, s.canonical);
		api_job_spec_free(&s);
	} else {
		printf("%s ERR %d %s %s | %s\n", name, e.http_status, e.code, e.path, e.message);
	}
	return ok;
}

static void run_root(const char *tag, json_t *root)
{
	char *t = json_dumps(root, JSON_COMPACT);
	if (t)
		one(tag, t);
	free(t);
}

/* Every key of obj dropped, replaced by each bad value, an unknown key added; nested objects
 * and the first element of arrays likewise, to depth 3. */
static void mutate_at(const char *kind, json_t *root, json_t *obj, const char *where, int depth)
{
	static const char *bad[] = {"null",
				    "\"x\"",
				    "-1",
				    "0",
				    "1e30",
				    "\"5 kg\"",
				    "2.5",
				    "[]",
				    "{}",
				    "true",
				    "\"12 in\"",
				    "\"300 rpm\"",
				    "\"a-string-longer-than-any-word-of-an-enum-row\"",
				    NULL};
	char tag[512];
	if (json_is_object(obj)) {
		const char *key, *keys[64];
		json_t *v;
		void *tmp;
		int nk = 0;
		json_object_set_new(obj, "zz_unknown", json_integer(1));
		snprintf(tag, sizeof tag, "%s %s.+unknown", kind, where);
		run_root(tag, root);
		json_object_del(obj, "zz_unknown");
		json_object_foreach_safe(obj, tmp, key, v) if (nk < 64) keys[nk++] = key;
		for (int i = 0; i < nk; i++) {
			json_t *orig = json_incref(json_object_get(obj, keys[i]));
			char k2[128];
			snprintf(k2, sizeof k2, "%s", keys[i]);
			json_object_del(obj, k2);
			snprintf(tag, sizeof tag, "%s %s.%s drop", kind, where, k2);
			run_root(tag, root);
			for (int b = 0; bad[b]; b++) {
				json_object_set_new(obj, k2, json_loads(bad[b], JSON_DECODE_ANY, NULL));
				snprintf(tag, sizeof tag, "%s %s.%s=%s", kind, where, k2, bad[b]);
				run_root(tag, root);
			}
			json_object_set(obj, k2, orig);
			if (depth < 3 && (json_is_object(orig) || json_is_array(orig))) {
				char w2[256];
				snprintf(w2, sizeof w2, "%s.%s", where, k2);
				mutate_at(kind, root, orig, w2, depth + 1);
			}
			json_decref(orig);
		}
	} else if (json_is_array(obj) && json_array_size(obj) > 0) {
		json_t *first = json_array_get(obj, 0);
		char w2[256];
		snprintf(w2, sizeof w2, "%s[0]", where);
		if (json_is_object(first)) {
			mutate_at(kind, root, first, w2, depth + 1);
		} else {
			json_t *orig = json_incref(first);
			for (int b = 0; bad[b]; b++) {
				json_array_set_new(obj, 0, json_loads(bad[b], JSON_DECODE_ANY, NULL));
				snprintf(tag, sizeof tag, "%s %s=%s", kind, w2, bad[b]);
				run_root(tag, root);
			}
			json_array_set(obj, 0, orig);
			json_decref(orig);
		}
	}
}

static int cmp(const void *a, const void *b)
{
	return strcmp(*(char *const *)a, *(char *const *)b);
}

static void examples(void)
{
	json_t *k = json_loads(api_kinds_json(), 0, NULL), *row;
	size_t i;
	json_array_foreach(json_object_get(k, "kinds"), i, row)
	{
		const char *kind = json_string_value(json_object_get(row, "kind"));
		char *t = json_dumps(json_object_get(row, "example"), JSON_COMPACT);
		if (t)
			one(kind, t);
		free(t);
		json_t *ex = json_deep_copy(json_object_get(row, "example"));
		if (!json_object_get(ex, "params"))
			json_object_set_new(ex, "params", json_object());
		mutate_at(kind, ex, json_object_get(ex, "params"), "params", 0);
		if (json_object_get(ex, "model"))
			mutate_at(kind, ex, json_object_get(ex, "model"), "model", 1);
		json_decref(ex);
	}
	json_decref(k);
}

static void cases(const char *dir)
{
	DIR *d = opendir(dir);
	struct dirent *de;
	char *names[SNAP_MAX_CASES];
	int n = 0;
	while (d && (de = readdir(d)) && n < SNAP_MAX_CASES)
		if (strstr(de->d_name, ".json"))
			names[n++] = strdup(de->d_name);
	if (d)
		closedir(d);
	qsort(names, (size_t)n, sizeof *names, cmp);
	for (int j = 0; j < n; j++) {
		char path[4096];
		snprintf(path, sizeof path, "%s/%s", dir, names[j]);
		json_t *c = json_load_file(path, 0, NULL), *r = json_object_get(c, "request");
		char *t = json_dumps(r ? r : c, JSON_COMPACT);
		/* an accepted case's params mutated too (the examples show one variant per kind) */
		if (t && one(names[j], t) && json_is_object(json_object_get(r ? r : c, "params")))
			mutate_at(names[j], r ? r : c, json_object_get(r ? r : c, "params"), "params", 0);
		free(t);
		json_decref(c);
		free(names[j]);
	}
}

int main(int argc, char **argv)
{
	examples();
	for (int a = 1; a < argc; a++)
		cases(argv[a]);
	return 0;
}
