/* server/decimate.c: large time series of a result thinned for its JSON answer (issue 18), so no
 * result answers tens of MB by default; ?full=1 gives the stored result and ?format=csv the table.
 *
 * Only a result whose JSON is over SRV_RESULT_JSON_FULL_MAX is touched. In it, every object's
 * arrays of numbers longer than SRV_RESULT_SERIES_POINTS are series; series of one length in one
 * object (time_s[], bit_force[], bit_displacement[]) are thinned together, keeping every k-th
 * sample from the first and the last one, so that they stay aligned point for point and the
 * kept samples are exact values of the full series (no averaging: a reader can compare them with
 * the CSV). The object then says so: "decimated": {"stride", "points", "samples", "series",
 * "full"}. */
#include "http_int.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Depth of objects walked: results nest a few levels (simulation inside a result). */
#define DECIMATE_MAX_DEPTH 16

static int is_series(const json_t *a)
{
	size_t n = json_array_size(a);
	if (!json_is_array(a) || n <= SRV_RESULT_SERIES_POINTS)
		return 0;
	for (size_t i = 0; i < n; i++)
		if (!json_is_number(json_array_get(a, i)))
			return 0;
	return 1;
}

/* Every k-th element of a from 0, and the last: a new array (NULL on memory failure). */
static json_t *thin(const json_t *a, size_t k)
{
	size_t n = json_array_size(a);
	json_t *out = json_array();
	for (size_t i = 0; out && i < n; i += k)
		if (json_array_append(out, json_array_get(a, i)) != 0) {
			json_decref(out);
			return NULL;
		}
	if (out && (n - 1) % k != 0 && json_array_append(out, json_array_get(a, n - 1)) != 0) {
		json_decref(out);
		return NULL;
	}
	return out;
}

/* Thins the series of object o (and of the objects below it); *changed set when any was. */
static int decimate_object(json_t *o, const char *full, int depth, int *changed)
{
	const char *key;
	json_t *v;
	if (depth > DECIMATE_MAX_DEPTH)
		return 0;
	json_object_foreach(o, key, v) {
		if (json_is_object(v) && decimate_object(v, full, depth + 1, changed) != 0)
			return -1;
		if (json_is_array(v))
			for (size_t i = 0; i < json_array_size(v); i++)
				if (json_is_object(json_array_get(v, i)) &&
				    decimate_object(json_array_get(v, i), full, depth + 1, changed) != 0)
					return -1;
	}
	/* the longest series first: each length is one group */
	for (;;) {
		size_t n = 0;
		json_object_foreach(o, key, v) if (is_series(v) && json_array_size(v) > n) n = json_array_size(v);
		if (n == 0)
			return 0;
		size_t k = (n - 1 + SRV_RESULT_SERIES_POINTS - 2) / (SRV_RESULT_SERIES_POINTS - 1);
		json_t *names = json_array();
		size_t points = 0;
		void *tmp;
		json_object_foreach_safe(o, tmp, key, v) {
			if (!is_series(v) || json_array_size(v) != n)
				continue;
			json_t *t = thin(v, k);
			if (!t || !names || json_array_append_new(names, json_string(key)) != 0) {
				json_decref(t);
				json_decref(names);
				return -1;
			}
			points = json_array_size(t);
			json_object_set_new(o, key, t);
		}
		json_t *d = json_pack("{s:I, s:I, s:I, s:o, s:s}", "stride", (json_int_t)k, "points",
				      (json_int_t)points, "samples", (json_int_t)n, "series", names, "full", full);
		if (!d || json_object_set_new(o, json_object_get(o, "decimated") ? "decimated_series" : "decimated",
					      d) != 0)
			return -1;
		*changed = 1;
	}
}

int http_result_decimate(const char *job_id, const char *json, size_t len, char **out)
{
	int result = -1;
	char full[96];
	json_t *root = NULL;
	*out = NULL;
	if (len <= SRV_RESULT_JSON_FULL_MAX)
		return 0;
	if (!(root = json_loadb(json, len, 0, NULL)) || !json_is_object(root))
		goto out;
	snprintf(full, sizeof full, "/api/v1/jobs/%s/result?full=1", job_id);
	int changed = 0;
	if (decimate_object(root, full, 0, &changed) != 0)
		goto out;
	result = 0;
	if (changed && !(*out = json_dumps(root, JSON_COMPACT | JSON_REAL_PRECISION(12))))
		result = -1;
out:
	json_decref(root);
	return result;
}
