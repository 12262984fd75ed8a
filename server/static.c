/* server/static.c: the dashboard's files, a fixed compiled-in list loaded at start. A URL
 * either equals one of these paths or is not a file: no path is ever built from a URL, so
 * no traversal is possible. */
#include "srv.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static srv_static_file srv_static_files[] = {
	{"/", "index.html", "text/html; charset=utf-8", NULL, 0},
	{"/index.html", "index.html", "text/html; charset=utf-8", NULL, 0},
	{"/app.js", "app.js", "text/javascript; charset=utf-8", NULL, 0},
	{"/style.css", "style.css", "text/css; charset=utf-8", NULL, 0},
	{"/vendor/uPlot.iife.min.js", "vendor/uPlot.iife.min.js", "text/javascript; charset=utf-8", NULL, 0},
	{"/vendor/uPlot.min.css", "vendor/uPlot.min.css", "text/css; charset=utf-8", NULL, 0},
};
#define SRV_NSTATIC ((int)(sizeof srv_static_files / sizeof srv_static_files[0]))

static int static_read(const char *path, char **data, size_t *len)
{
	int result = -1;
	char *buf = NULL;
	FILE *f = fopen(path, "rb");
	if (!f)
		goto out;
	buf = malloc(SRV_MAX_STATIC_FILE + 1);
	if (!buf)
		goto out;
	size_t n = fread(buf, 1, SRV_MAX_STATIC_FILE + 1, f);
	if (ferror(f) || n > SRV_MAX_STATIC_FILE)
		goto out;
	*data = buf;
	*len = n;
	buf = NULL;
	result = 0;
out:
	free(buf);
	if (f)
		fclose(f);
	return result;
}

static int srv_static_missing = SRV_NSTATIC; /* files not loaded by the last srv_static_load */

void srv_static_load(const char *dir)
{
	srv_static_missing = 0;
	for (int i = 0; i < SRV_NSTATIC; i++) {
		srv_static_file *f = &srv_static_files[i];
		char path[SRV_MAX_FSPATH + 64];
		snprintf(path, sizeof path, "%s/%s", dir, f->file);
		free(f->data);
		f->data = NULL;
		f->len = 0;
		if (static_read(path, &f->data, &f->len) != 0) {
			srv_log("server", "static=missing file=\"%s\"", path);
			srv_static_missing++;
		}
	}
	if (srv_static_missing)
		srv_log("server",
			"level=warning static=incomplete dir=\"%s\" missing=%d msg=\"the dashboard "
			"cannot draw its charts: run make (it copies the pinned uPlot into "
			"static/vendor/) or make install, or set static = DIR in the config "
			"file\"",
			dir, srv_static_missing);
}

int srv_static_complete(void)
{
	return srv_static_missing == 0;
}

const srv_static_file *srv_static_find(const char *url)
{
	for (int i = 0; i < SRV_NSTATIC; i++)
		if (strcmp(url, srv_static_files[i].url) == 0)
			return &srv_static_files[i];
	return NULL;
}
