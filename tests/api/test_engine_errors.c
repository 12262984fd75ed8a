/* tests/api/test_engine_errors.c: every engine status that can end a job becomes an error
 * that names the request part to change and says what to change (issue 13), with the
 * engine's own sentence kept and the codes the HTTP layer maps (engine_error, timeout,
 * cancelled). */
#include "api_int.h"
#include "check.h"

#include <string.h>

int main(void)
{
	const int statuses[] = {ENG_EINVAL, ENG_ENOMEM,  ENG_ESING, ENG_EMAXITER,
				ENG_ELAPACK, ENG_ERANGE, ENG_EUNSUPPORTED};
	for (size_t i = 0; i < sizeof statuses / sizeof statuses[0]; i++) {
		api_error err;
		memset(&err, 0, sizeof err);
		api_error_engine(&err, statuses[i], "modal.axial");
		CHECK(strcmp(err.code, "engine_error") == 0, "status %d: code engine_error (%s)",
		      statuses[i], err.code);
		CHECK(strncmp(err.path, "model", 5) == 0 || strncmp(err.path, "params", 6) == 0,
		      "status %d: the path names the model or params (%s)", statuses[i], err.path);
		CHECK(strstr(err.message, eng_strerror(statuses[i])) != NULL,
		      "status %d: the engine's sentence is kept: %s", statuses[i], err.message);
		/* the advice follows the engine's sentence: "<kind>: <engine>: <advice>" */
		const char *adv = strstr(err.message, eng_strerror(statuses[i]));
		CHECK(adv && strlen(adv) > strlen(eng_strerror(statuses[i])) + 20,
		      "status %d: the message says what to change", statuses[i]);
	}
	api_error err;
	memset(&err, 0, sizeof err);
	api_error_engine(&err, ENG_ETIME, "whirl.fem");
	CHECK(strcmp(err.code, "timeout") == 0 && strcmp(err.path, "params") == 0,
	      "a deadline: code timeout, path params (%s, %s)", err.code, err.path);
	memset(&err, 0, sizeof err);
	api_error_engine(&err, ENG_ECANCEL, "whirl.fem");
	CHECK(strcmp(err.code, "cancelled") == 0 && err.path[0] == '\0',
	      "a cancel is nobody's input: code cancelled, no path");
	return check_failures ? 1 : 0;
}
