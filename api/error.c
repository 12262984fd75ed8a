/* api/error.c: the api_error a client sees ({"error":{"code","message","path"}}) and the
 * mapping of engine statuses to it. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api_int.h"

void api_error_set(api_error *err, int http_status, const char *code, const char *path, const char *fmt, ...)
{
	va_list ap;
	if (!err)
		return;
	err->http_status = http_status;
	snprintf(err->code, sizeof err->code, "%s", code ? code : "");
	snprintf(err->path, sizeof err->path, "%s", path ? path : "");
	api_utf8_trim(err->path);
	va_start(ap, fmt);
	vsnprintf(err->message, sizeof err->message, fmt, ap);
	va_end(ap);
	api_utf8_trim(err->message);
}

/* Builds the body with plain malloc (the contract says caller frees with free()), so it
 * works even when jansson's allocator is failing: this is the answer to an out-of-memory. */
char *api_error_json(const api_error *err)
{
	api_buf b;
	const char *fields[3] = {err->code, err->message, err->path};
	const char *names[3] = {"code", "message", "path"};
	api_buf_init(&b, 4096);
	api_buf_printf(&b, "{\"error\":{");
	for (int f = 0; f < 3; f++) {
		if (f == 2 && err->path[0] == '\0')
			break;
		api_buf_printf(&b, "%s\"%s\":\"", f ? "," : "", names[f]);
		for (const unsigned char *c = (const unsigned char *)fields[f]; *c; c++) {
			if (*c == '"' || *c == '\\')
				api_buf_printf(&b, "\\%c", *c);
			else if (*c < 0x20)
				api_buf_printf(&b, "\\u%04x", *c);
			else
				api_buf_append(&b, (const char *)c, 1);
		}
		api_buf_append(&b, "\"", 1);
	}
	api_buf_printf(&b, "}}");
	return api_buf_steal(&b);
}

/* What a user can change when the engine gives up with a status (issue 13: every engine
 * failure names the input that causes it and what to change): the request part it points
 * at, and the advice. The engine's own sentence (eng_strerror) comes first. */
static const struct {
	int status;
	const char *path;
	const char *advice;
} api_engine_advice[] = {
	{ENG_EINVAL, "model",
	 "an input is outside the engine's domain: every length, diameter, stiffness, mass and "
	 "inertia of the model must be finite and positive"},
	{ENG_ENOMEM, "params",
	 "the job needs more memory than a worker may use: ask for fewer modes or points, a "
	 "shorter duration or a coarser mesh"},
	{ENG_ESING, "model",
	 "the model is degenerate for this analysis at one frequency or load: change a section "
	 "length or a stiffness by a small amount and submit again (and report the request: "
	 "the engine should handle it exactly)"},
	{ENG_EMAXITER, "params",
	 "loosen params.tolerance where the kind has one, or ask for fewer modes or a lower "
	 "max_frequency"},
	{ENG_ELAPACK, "model",
	 "a linear-algebra routine refused the model's matrices: check for extreme ratios of "
	 "stiffness or length between neighbouring parts of the model"},
	{ENG_ERANGE, "params",
	 "ask for fewer modes, points or samples, or a shorter duration"},
	{ENG_EUNSUPPORTED, "model",
	 "remove the part of the model or params this kind cannot use (see GET /api/v1/kinds)"},
};

void api_error_engine(api_error *err, int status, const char *what)
{
	if (status == ENG_ECANCEL) {
		api_error_set(err, 500, "cancelled", "", "%s: the job was cancelled", what);
		return;
	}
	if (status == ENG_ETIME) {
		api_error_set(err, 500, "timeout", "params",
			      "%s: the job ran past its deadline: ask for less work (fewer modes or "
			      "points, a shorter duration, a looser tolerance), or split it into a batch",
			      what);
		return;
	}
	/* engine_error is 500 in server/status.c, the table of HTTP statuses */
	for (size_t i = 0; i < sizeof api_engine_advice / sizeof api_engine_advice[0]; i++)
		if (api_engine_advice[i].status == status) {
			api_error_set(err, 500, "engine_error", api_engine_advice[i].path, "%s: %s: %s",
				      what, eng_strerror(status), api_engine_advice[i].advice);
			return;
		}
	api_error_set(err, 500, "engine_error", "", "%s: %s", what, eng_strerror(status));
}
