/* server/static.c: the dashboard's files, every file of the static folder (and of its
 * subfolders, static/js/ and static/vendor/, up to SRV_MAX_STATIC_DEPTH) whose type is known,
 * read into memory at start. A URL either equals one of the loaded paths or is not a file: no
 * path is ever built from a URL, so no traversal is possible. */
#include "srv.h"

#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

/* The files without which the dashboard cannot work: health says "incomplete" when one is
 * missing (the ES modules of static/js/ are loaded by app.js; the chart library by the page). */
static const char *const srv_static_required[] = {
	"index.html", "app.js", "style.css", "vendor/uPlot.iife.min.js", "vendor/uPlot.min.css",
};
#define SRV_NREQUIRED ((int)(sizeof srv_static_required / sizeof srv_static_required[0]))

/* Content types by file extension; a file of another type is not served. */
static const struct {
	const char *ext, *type;
} srv_static_types[] = {
	{".html", "text/html; charset=utf-8"},  {".js", "text/javascript; charset=utf-8"},
	{".mjs", "text/javascript; charset=utf-8"}, {".css", "text/css; charset=utf-8"},
	{".json", "application/json"},          {".svg", "image/svg+xml"},
	{".png", "image/png"},                  {".ico", "image/x-icon"},
	{".txt", "text/plain; charset=utf-8"},
};

typedef struct {
	srv_static_file f;
	char url[SRV_MAX_STATIC_NAME * (SRV_MAX_STATIC_DEPTH + 1) + 2]; /* "/js/units.js" */
} static_entry;

static static_entry srv_static_files[SRV_MAX_STATIC_FILES + 1]; /* + "/" for index.html */
static int srv_nstatic;
static int srv_static_missing = SRV_NREQUIRED; /* required files not loaded by the last load */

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

/* The content type of a file name, or NULL when it is not served. */
static const char *static_type(const char *name)
{
	const char *dot = strrchr(name, '.');
	for (size_t i = 0; dot && i < sizeof srv_static_types / sizeof srv_static_types[0]; i++)
		if (strcmp(dot, srv_static_types[i].ext) == 0)
			return srv_static_types[i].type;
	return NULL;
}

/* 1 for a name the dashboard may use: letters, digits, '.', '_', '-', not starting with '.'
 * (no hidden files, no "..", nothing a URL would have to escape). */
static int static_name_ok(const char *name)
{
	size_t n = strlen(name);
	if (n == 0 || n >= SRV_MAX_STATIC_NAME || name[0] == '.')
		return 0;
	for (size_t i = 0; i < n; i++) {
		char c = name[i];
		if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
		      c == '.' || c == '_' || c == '-'))
			return 0;
	}
	return 1;
}

/* Adds the file at path as URL url; logs and skips it when it cannot be read or the table is
 * full. */
static void static_add(const char *path, const char *url, const char *type)
{
	if (srv_nstatic >= SRV_MAX_STATIC_FILES) {
		srv_log("server", "level=warning static=skipped file=\"%s\" msg=\"more than %d files\"",
			path, SRV_MAX_STATIC_FILES);
		return;
	}
	static_entry *e = &srv_static_files[srv_nstatic];
	memset(e, 0, sizeof *e);
	snprintf(e->url, sizeof e->url, "%s", url);
	e->f.url = e->url;
	e->f.file = e->url + 1;
	e->f.content_type = type;
	if (static_read(path, &e->f.data, &e->f.len) != 0) {
		srv_log("server", "static=unreadable file=\"%s\"", path);
		return;
	}
	srv_nstatic++;
}

/* Every served file of dir (URL prefix base, "" at the top) and, depth permitting, of its
 * subfolders. */
static void static_scan(const char *dir, const char *base, int depth)
{
	DIR *d = opendir(dir);
	if (!d) {
		srv_log("server", "static=missing dir=\"%s\" error=\"%s\"", dir, strerror(errno));
		return;
	}
	struct dirent *de;
	while ((de = readdir(d)) != NULL) {
		if (!static_name_ok(de->d_name))
			continue;
		char path[SRV_MAX_FSPATH + SRV_MAX_STATIC_NAME + 2];
		char url[sizeof srv_static_files[0].url];
		struct stat sb;
		snprintf(path, sizeof path, "%s/%s", dir, de->d_name);
		snprintf(url, sizeof url, "%s/%s", base, de->d_name);
		if (stat(path, &sb) != 0)
			continue;
		if (S_ISDIR(sb.st_mode) && depth < SRV_MAX_STATIC_DEPTH)
			static_scan(path, url, depth + 1);
		else if (S_ISREG(sb.st_mode) && static_type(de->d_name))
			static_add(path, url, static_type(de->d_name));
	}
	closedir(d);
}

void srv_static_load(const char *dir)
{
	for (int i = 0; i < srv_nstatic; i++)
		if (strcmp(srv_static_files[i].url, "/") != 0)
			free(srv_static_files[i].f.data);
	srv_nstatic = 0;
	static_scan(dir, "", 0);
	/* "/" is the page itself (shares its data) */
	const srv_static_file *index = srv_static_find("/index.html");
	if (index) {
		static_entry *e = &srv_static_files[srv_nstatic++];
		e->f = *index;
		snprintf(e->url, sizeof e->url, "/");
		e->f.url = e->url;
	}
	srv_static_missing = 0;
	for (int i = 0; i < SRV_NREQUIRED; i++) {
		char url[SRV_MAX_STATIC_NAME * 2];
		snprintf(url, sizeof url, "/%s", srv_static_required[i]);
		if (!srv_static_find(url)) {
			srv_log("server", "static=missing file=\"%s/%s\"", dir, srv_static_required[i]);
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
	for (int i = 0; i < srv_nstatic; i++)
		if (strcmp(url, srv_static_files[i].url) == 0)
			return &srv_static_files[i].f;
	return NULL;
}
