/* api/job.c: a job request from raw bytes to a validated canonical spec (api_job_prepare),
 * a canonical request to result JSON (api_job_run), results to CSV; the api version. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fmt.h"
#include "kinds.h"
#include "upload.h"

/* Enters every cache key: bump API_REVISION whenever the canonical form or any result
 * changes meaning, so that stored results of the old form are not served. */
#define API_REVISION "1"

const char *api_version(void)
{
	return "drilldyn-api/" API_REVISION " engine/" ENG_VERSION;
}

int api_json_depth(const char *s, size_t len)
{
	int depth = 0, max = 0, in_str = 0;
	for (size_t i = 0; i < len; i++) {
		char c = s[i];
		if (in_str) {
			if (c == '\\')
				i++;
			else if (c == '"')
				in_str = 0;
		} else if (c == '"') {
			in_str = 1;
		} else if (c == '[' || c == '{') {
			if (++depth > max)
				max = depth;
		} else if (c == ']' || c == '}') {
			depth--;
		}
	}
	return max;
}

/* Parses body into *root: 413 too large, 400 malformed (syntax, duplicate keys, bad
 * UTF-8), 422 numbers out of range or nesting past the limit. */
static int load(const char *body, size_t len, json_t **root, api_error *err)
{
	json_error_t je;
	*root = NULL;
	if (len > API_MAX_BODY_BYTES) {
		api_error_set(err, 413, "too_large", "",
			      "the request is %zu bytes; at most %u are "
			      "accepted",
			      len, API_MAX_BODY_BYTES);
		return -1;
	}
	*root = json_loadb(body, len, JSON_REJECT_DUPLICATES, &je);
	if (!*root) {
		enum json_error_code c = json_error_code(&je);
		/* jansson reports a failed allocation as out_of_memory, or as an unknown error with
		 * no text when its lexer could not even start */
		if (c == json_error_out_of_memory || (c == json_error_unknown && je.text[0] == '\0'))
			api_error_set(err, 500, "out_of_memory", "", "out of memory reading the request");
		else if (c == json_error_stack_overflow)
			api_error_set(err, 422, "limit_exceeded", "",
				      "the request nests arrays and objects deeper than %d levels",
				      API_MAX_JSON_DEPTH);
		else if (c == json_error_numeric_overflow)
			api_error_set(err, 422, "invalid_value", "",
				      "a number is out of range at line %d, column %d: %s", je.line,
				      je.column, je.text);
		else
			api_error_set(err, 400, "invalid_json", "",
				      "the request is not valid JSON (line %d, column %d): %s", je.line,
				      je.column, je.text);
		return -1;
	}
	if (api_json_depth(body, len) > API_MAX_JSON_DEPTH) {
		api_error_set(err, 422, "limit_exceeded", "",
			      "the request nests arrays and objects deeper than %d levels",
			      API_MAX_JSON_DEPTH);
		json_decref(*root);
		*root = NULL;
		return -1;
	}
	return 0;
}

/* The kind of a request object: 422 missing_field, invalid_value or unknown_kind. */
static const api_kind *request_kind(const json_t *root, api_error *err)
{
	const json_t *kv = json_object_get(root, "kind");
	const api_kind *k;
	if (!kv) {
		api_error_set(err, 422, "missing_field", "kind", "kind is required (one of %s)",
			      api_kind_names());
		return NULL;
	}
	if (!json_is_string(kv) || json_string_length(kv) > API_MAX_STRING_CHARS ||
	    strlen(json_string_value(kv)) != json_string_length(kv)) {
		api_error_set(err, 422, "invalid_value", "kind", "kind must be one of %s", api_kind_names());
		return NULL;
	}
	if (!(k = api_kind_find(json_string_value(kv)))) {
		api_error_set(err, 422, "unknown_kind", "kind", "unknown kind \"%s\"; known kinds: %s",
			      json_string_value(kv), api_kind_names());
		return NULL;
	}
	return k;
}

/* The parsed model, or NULL when the request had none. */
static const api_model *model_or_null(const api_model *m)
{
	return m->canonical ? m : NULL;
}

/* Checks the top level, parses the model and normalises the params: the work shared by
 * prepare and run. *model is left empty when the request has none (API_KIND_NO_MODEL,
 * or API_KIND_MODEL_OPTIONAL without one). */
static int request_parse(const json_t *root, const api_kind **kind, api_model *model, json_t **canon_params,
			 api_error *err)
{
	static const char *const keys[] = {"kind", "model", "params", "label", NULL};
	static const char *const keys_nomodel[] = {"kind", "params", "label", NULL};
	const json_t *mv, *pv;
	api_path p;
	const api_kind *k;

	memset(model, 0, sizeof *model);
	*canon_params = NULL;
	api_path_init(&p, "");
	if (!json_is_object(root)) {
		api_error_set(err, 422, "invalid_value", "",
			      "the request must be an object {\"kind\", \"model\", \"params\"}");
		return -1;
	}
	if (!(k = request_kind(root, err)))
		return -1;
	if ((k->flags & API_KIND_NO_MODEL) && json_object_get(root, "model")) {
		api_error_set(err, 422, "unknown_field", "model", "model: %s takes no drillstring model",
			      k->name);
		return -1;
	}
	if (api_check_object(root, (k->flags & API_KIND_NO_MODEL) ? keys_nomodel : keys, &p, err) != 0)
		return -1;
	mv = json_object_get(root, "model");
	if (mv && json_is_null(mv) && (k->flags & API_KIND_MODEL_OPTIONAL))
		mv = NULL;
	if (!mv && !(k->flags & (API_KIND_NO_MODEL | API_KIND_MODEL_OPTIONAL))) {
		api_error_set(err, 422, "missing_field", "model", "model is required by %s", k->name);
		return -1;
	}
	if (mv) {
		api_path_init(&p, "model");
		if (api_model_parse(mv, &p, model, err) != 0)
			return -1;
	}
	pv = json_object_get(root, "params");
	if (pv && json_is_null(pv))
		pv = NULL;
	if (pv && !json_is_object(pv)) {
		api_error_set(err, 422, "invalid_value", "params", "params must be an object");
		goto fail;
	}
	if (k->normalise(k, model_or_null(model), pv, canon_params, err) != 0)
		goto fail;
	*kind = k;
	return 0;
fail:
	api_model_free(model);
	return -1;
}

void api_job_spec_free(api_job_spec *s)
{
	if (!s)
		return;
	api_free(s->canonical);
	api_free(s->label);
	memset(s, 0, sizeof *s);
}

int api_job_prepare(const char *body, size_t len, api_job_spec *out, api_error *err)
{
	json_t *root = NULL, *canon = NULL, *params = NULL;
	api_model model;
	const api_kind *k = NULL;
	api_job_spec s;
	const json_t *lv;
	int result = -1;

	memset(&s, 0, sizeof s);
	memset(&model, 0, sizeof model);
	memset(out, 0, sizeof *out);
	if (load(body, len, &root, err) != 0)
		goto out;
	if (request_parse(root, &k, &model, &params, err) != 0)
		goto out;
	lv = json_object_get(root, "label");
	if (lv && !json_is_null(lv)) {
		if (!json_is_string(lv) || json_string_length(lv) > API_MAX_LABEL_CHARS ||
		    strlen(json_string_value(lv)) != json_string_length(lv)) {
			api_error_set(err, 422, "invalid_value", "label",
				      "label must be a string of at most %d characters", API_MAX_LABEL_CHARS);
			goto out;
		}
		if (!(s.label = api_strdup(json_string_value(lv))))
			goto oom;
	}
	s.cost = k->cost(k, model_or_null(&model), params);
	if (!(s.cost <= API_MAX_JOB_COST_S)) {
		api_error_set(err, 422, "too_costly", "params",
			      "this %s job is estimated at %.0f s of computing, over the limit of "
			      "%.0f s; ask for fewer modes or points, or a simpler model",
			      k->name, s.cost, API_MAX_JOB_COST_S);
		goto out;
	}
	if (!(canon = json_pack("{s:s,s:O}", "kind", k->name, "params", params)))
		goto oom;
	if (model.canonical && json_object_set(canon, "model", model.canonical) != 0)
		goto oom;
	if (!(s.canonical = api_canonical_dump(canon)))
		goto oom;
	api_cache_key(s.canonical, s.cache_key);
	snprintf(s.kind, sizeof s.kind, "%s", k->name);
	*out = s;
	memset(&s, 0, sizeof s);
	result = 0;
	goto out;
oom:
	api_error_set(err, 500, "out_of_memory", "", "out of memory while reading the request");
out:
	api_job_spec_free(&s);
	api_model_free(&model);
	json_decref(params);
	json_decref(canon);
	json_decref(root);
	return result;
}

/* A kind that does not honour model.well says so in the result's "ignored" list (made when
 * the kind has none), as the kinds list the other model parts they do not use. 0 or -1. */
static int ignore_well(json_t *res)
{
	json_t *l = json_object_get(res, "ignored");
	int oom = 0;
	if (!json_is_array(l)) {
		if (!(l = json_array()) || json_object_set_new(res, "ignored", l) != 0)
			return -1;
	}
	api_ignore_path(l, 1, "model.well", -1, &oom);
	return oom ? -1 : 0;
}

int api_job_run(const char *canonical, const char *uploads_dir, const eng_control *ctl, char **result_json,
		api_error *err)
{
	json_t *root = NULL, *params = NULL, *res = NULL;
	api_model model;
	const api_kind *k = NULL;
	api_run_ctx ctx;
	int result = -1;

	*result_json = NULL;
	memset(&model, 0, sizeof model);
	if (load(canonical, strlen(canonical), &root, err) != 0 ||
	    request_parse(root, &k, &model, &params, err) != 0)
		goto out;
	if ((k->flags & API_KIND_UPLOADS) && !uploads_dir) {
		api_error_set(err, 500, "engine_error", "",
			      "%s reads uploaded logs, but no uploads folder was given", k->name);
		goto out;
	}
	ctx.model = model_or_null(&model);
	ctx.uploads_dir = uploads_dir;
	ctx.ctl = ctl;
	if (k->run(k, &ctx, params, &res, err) != 0)
		goto out;
	if (model.survey.n > 0 && !(k->flags & API_KIND_WELL) && ignore_well(res) != 0) {
		api_error_set(err, 500, "engine_error", "", "%s: out of memory building the result", k->name);
		goto out;
	}
	/* the same bytes as json_dumps(JSON_COMPACT | JSON_REAL_PRECISION(12)), without printf */
	if (json_object_set_new(res, "kind", json_string(k->name)) != 0 ||
	    !(*result_json = api_json_dump(res, 12, 0, API_MAX_RESULT_BYTES))) {
		api_error_set(err, 500, "engine_error", "",
			      "%s: the result could not be serialised (memory or over %u bytes)", k->name,
			      API_MAX_RESULT_BYTES);
		goto out;
	}
	result = 0;
out:
	api_model_free(&model);
	json_decref(res);
	json_decref(params);
	json_decref(root);
	return result;
}

int api_result_csv(const char *kind, const char *result_json, char **csv, api_error *err)
{
	const api_kind *k = api_kind_find(kind ? kind : "");
	json_t *res = NULL;
	api_buf b;
	int result = -1;

	*csv = NULL;
	api_buf_init(&b, API_MAX_RESULT_BYTES);
	if (!k) {
		api_error_set(err, 422, "unknown_kind", "kind", "unknown kind \"%s\"", kind ? kind : "");
		goto out;
	}
	if (!k->csv) {
		api_error_set(err, 422, "no_table", "", "%s results have no table", k->name);
		goto out;
	}
	if (!(res = json_loads(result_json, 0, NULL))) {
		api_error_set(err, 500, "engine_error", "", "the stored %s result is not JSON", k->name);
		goto out;
	}
	if (k->csv(k, res, &b, err) != 0)
		goto out;
	if (!(*csv = api_buf_steal(&b))) {
		api_error_set(err, 500, "engine_error", "", "out of memory writing the table");
		goto out;
	}
	result = 0;
out:
	api_buf_free(&b);
	json_decref(res);
	return result;
}

int api_job_check_uploads(const api_job_spec *spec, const char *uploads_dir, api_error *err)
{
	json_t *root = NULL;
	int result = 0;
	const api_kind *k = api_kind_find(spec->kind);
	/* only an uploads kind has params.upload (normalise refuses unknown fields): the
	 * others need no reparse of the canonical text */
	if (!k || !uploads_dir || (!(k->flags & API_KIND_UPLOADS) && !k->check_upload))
		return 0;
	if (load(spec->canonical, strlen(spec->canonical), &root, err) != 0)
		return -1;
	const json_t *params = json_object_get(root, "params");
	const char *id = json_string_value(json_object_get(params, "upload"));
	if (id) {
		/* normalise has checked the id's characters: it names a file, never a path */
		char path[4096];
		if (api_upload_file(uploads_dir, id, path, sizeof path, err) != 0) {
			result = -1;
			goto out;
		}
	}
	if (k->check_upload)
		result = k->check_upload(k, params, uploads_dir, err);
out:
	json_decref(root);
	return result;
}
