/* server/upload_fetch.c: with a shared store, the upload a request names (params.upload)
 * is fetched from the store into this node's --data/uploads before it is checked or run. */
#include "srv.h"

#include <jansson.h>
#include <string.h>

int srv_upload_ensure(store *st, const char *canonical, const char *uploads_dir)
{
	int result = STORE_OK;
	json_t *root = NULL;
	if (!store_is_shared(st) || !canonical)
		goto out;
	if (!(root = json_loads(canonical, 0, NULL)))
		goto out; /* not JSON: validation reports it, this has nothing to fetch */
	const char *id = json_string_value(json_object_get(json_object_get(root, "params"),
							   "upload"));
	/* an id is 64 hex digits (normalise checked it for a request; a batch case's canonical
	 * is the same); anything else names no upload and is left to the check to refuse */
	if (id && strlen(id) == 64 && strspn(id, "0123456789abcdef") == 64)
		result = store_upload_fetch(st, id, uploads_dir);
out:
	json_decref(root);
	return result;
}
