/* tests/api/test_mutate.c: hostile requests by deterministic mutation (a fixed-seed cousin
 * of the libFuzzer target): each case request of tests/api/cases is cut, spliced and
 * sprinkled with hostile tokens; whatever comes in, api_job_prepare must answer a clean
 * error (400, 413, 422 or 500 with a code and valid error JSON) or a spec whose canonical
 * text is itself a request with the same canonical form and key. */
#include <dirent.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "api_int.h"
#include "check.h"

static uint64_t rng = 0x2385u;

static uint64_t next(void)
{
	rng ^= rng << 13;
	rng ^= rng >> 7;
	rng ^= rng << 17;
	return rng;
}

static const char *const tokens[] = {
    "\"",
    "{",
    "}",
    "[",
    "]",
    ",",
    ":",
    "null",
    "true",
    "1e999",
    "-0",
    "\"nan m\"",
    "\"rigid\"",
    "\"1e7 N\"",
    "\"12 furlong\"",
    "\"-5 m\"",
    "0",
    "\"\\u0000\"",
    "\"\xc3\"",
    "\"kind\"",
    "\"model\"",
    "\"sections\"",
    "[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[",
    "9223372036854775808",
    "\"modal.axial\"",
    "\"whirl.lumped\"",
    "{\"type\":\"stabilizer\",\"at\":\"1 m\"}",
    "1e-400",
};

/* One mutation of src (n bytes) into dst (cap bytes); returns the new length. */
static size_t mutate(const char *src, size_t n, char *dst, size_t cap)
{
	size_t len = n < cap ? n : cap;
	memcpy(dst, src, len);
	int edits = 1 + (int)(next() % 4);
	for (int e = 0; e < edits && len > 0; e++) {
		size_t at = (size_t)(next() % len);
		switch (next() % 4) {
		case 0: /* flip a byte */
			dst[at] = (char)(next() & 0xff);
			break;
		case 1: /* delete a run */ {
			size_t k = 1 + (size_t)(next() % 8);
			if (at + k > len)
				k = len - at;
			memmove(dst + at, dst + at + k, len - at - k);
			len -= k;
			break;
		}
		default: /* insert a token */ {
			const char *t = tokens[next() % (sizeof tokens / sizeof tokens[0])];
			size_t k = strlen(t);
			if (len + k > cap)
				break;
			memmove(dst + at + k, dst + at, len - at);
			memcpy(dst + at, t, k);
			len += k;
			break;
		}
		}
	}
	return len;
}

int main(void)
{
	char dir[512], path[1024];
	snprintf(dir, sizeof dir, "%s", __FILE__);
	char *slash = strrchr(dir, '/');
	snprintf(slash ? slash : dir, sizeof dir - (size_t)(slash ? slash - dir : 0), "/cases");
	DIR *d = opendir(dir);
	long runs = 0, accepted = 0, bad_error = 0, bad_canon = 0;
	char first[600] = "";
	static char buf[65536];
	CHECK(d != NULL, "cases folder %s opens", dir);
	for (struct dirent *de; d && (de = readdir(d));) {
		if (!strstr(de->d_name, ".json"))
			continue;
		snprintf(path, sizeof path, "%s/%s", dir, de->d_name);
		json_t *c = json_load_file(path, 0, NULL);
		json_t *text = json_object_get(c, "request_text");
		char *src = text ? strdup(json_string_value(text))
				 : json_dumps(json_object_get(c, "request"), JSON_COMPACT);
		json_decref(c);
		if (!src)
			continue;
		for (int i = 0; i < 40; i++) {
			size_t len = mutate(src, strlen(src), buf, sizeof buf);
			api_job_spec s, t;
			api_error e;
			memset(&e, 0, sizeof e);
			runs++;
			if (api_job_prepare(buf, len, &s, &e) == 0) {
				accepted++;
				int ok = api_job_prepare(s.canonical, strlen(s.canonical), &t, &e) == 0;
				if (!ok || strcmp(t.canonical, s.canonical) != 0 ||
				    strcmp(t.cache_key, s.cache_key) != 0)
					bad_canon++;
				if (ok)
					api_job_spec_free(&t);
				api_job_spec_free(&s);
				continue;
			}
			char *ej = api_error_json(&e);
			json_t *j = ej ? json_loads(ej, 0, NULL) : NULL;
			if (!e.code[0] || !j ||
			    (e.http_status != 400 && e.http_status != 413 && e.http_status != 422 &&
			     e.http_status != 500)) {
				if (!bad_error)
					snprintf(first, sizeof first, "%d %s: %s", e.http_status, e.code,
						 e.message);
				bad_error++;
			}
			json_decref(j);
			free(ej);
		}
		free(src);
	}
	if (d)
		closedir(d);
	CHECK(runs >= 4000, "%ld mutated requests (%ld accepted)", runs, accepted);
	CHECK(bad_error == 0, "every refusal is a clean 4xx/500 with a code and valid JSON (%ld not; %s)",
	      bad_error, first);
	CHECK(bad_canon == 0, "every accepted request's canonical form is a fixed point (%ld not)",
	      bad_canon);
	return check_done();
}
