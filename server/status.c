/* server/status.c: the one table from error codes (api/, store, server) to HTTP statuses
 * (STYLE.md: engine statuses reach HTTP through api/'s codes and this table only).
 * Every answer's status comes from here: api_error.http_status is api/'s own note and is
 * not read by the server. Engine statuses become api codes in api/error.c: ENG_ECANCEL
 * cancelled, ENG_ETIME timeout, every other engine_error; they end a job (stored on it,
 * shown in its "error") rather than answer a request. */
#include "srv.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

static const struct {
	const char *code;
	int http;
	int store_status; /* the store status that maps here, or -1 */
} srv_status_table[] = {
	/* request syntax */
	{"invalid_json", 400, -1},
	{"empty_body", 400, -1},
	{"bad_request", 400, -1},
	/* invalid values (api/ validation; engine limits surface as these) */
	{"unknown_field", 422, -1},
	{"invalid_value", 422, -1},
	{"missing_field", 422, -1},
	{"unknown_kind", 422, -1},
	{"unknown_unit", 422, -1},
	{"wrong_dimension", 422, -1},
	{"limit_exceeded", 422, -1},
	{"too_costly", 422, -1},
	{"invalid_log", 422, -1},
	{"no_table", 422, -1},
	{"unknown_upload", 422, -1},
	/* resources and methods */
	{"not_found", 404, STORE_ENOTFOUND},
	{"method_not_allowed", 405, -1},
	{"not_finished", 409, -1},
	{"conflict", 409, STORE_ECONFLICT},
	{"too_large", 413, -1},
	{"unauthorized", 401, -1},
	{"forbidden", 403, -1},
	{"rate_limited", 429, -1},
	{"quota_exceeded", 429, -1},
	{"budget_exceeded", 429, -1},
	{"auth_throttled", 429, -1},
	{"insufficient_storage", 507, STORE_ENOSPACE},
	{"unsupported_media_type", 415, -1},
	/* capacity */
	{"queue_full", 503, STORE_EFULL},
	{"shutting_down", 503, -1},
	{"store_unavailable", 503, STORE_EUNAVAILABLE},
	{"too_many_connections", 503, -1},
	{"too_many_waits", 503, -1},
	/* our side */
	{"database_error", 500, STORE_EDB},
	{"out_of_memory", 500, STORE_ENOMEM},
	{"engine_error", 500, -1},
	{"cancelled", 500, -1},
	{"timeout", 500, -1},
	{"io_error", 500, -1},
	{"internal", 500, -1},
};
#define SRV_NSTATUS ((int)(sizeof srv_status_table / sizeof srv_status_table[0]))

int srv_http_status(const char *code)
{
	for (int i = 0; code && i < SRV_NSTATUS; i++)
		if (strcmp(srv_status_table[i].code, code) == 0)
			return srv_status_table[i].http;
	srv_log("server", "warning=\"error code %s has no row in server/status.c: sent as 500\"",
		code ? code : "(none)");
	return 500;
}

void srv_store_error(api_error *err, int status, const char *what)
{
	const char *code = "internal";
	for (int i = 0; i < SRV_NSTATUS; i++)
		if (srv_status_table[i].store_status == status)
			code = srv_status_table[i].code;
	api_error_set(err, srv_http_status(code), code, "", "%s: %s", what,
		      store_strerror(status));
}

void srv_error(api_error *err, const char *code, const char *path, const char *fmt, ...)
{
	va_list ap;
	char msg[sizeof err->message];
	va_start(ap, fmt);
	vsnprintf(msg, sizeof msg, fmt, ap);
	va_end(ap);
	api_error_set(err, srv_http_status(code), code, path ? path : "", "%s", msg);
}
