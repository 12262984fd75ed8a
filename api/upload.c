/* api/upload.c: the upload id of a request and the log file it names (upload.h), written
 * once for every kind that reads uploads; and the column store: a log's channels as typed
 * binary columns, written while the upload is checked, read by jobs without parsing text.
 *
 * The column file (DATA/uploads/<id>.cols) is derived from the log and never the only copy:
 *   header (160 bytes, col_header) | ncols x api_log_column (name, unit) | blocks
 * A block holds block_rows rows (the last one fewer) as ncols arrays of float64, column after
 * column. Host byte order (the header's `order` tells; another order is rebuilt). The
 * header's check is the UMAC-64 (nettle) of every byte after the header under a fixed key: an
 * integrity check against torn writes and flipped bits at 3.5 GB/s, not an authenticity
 * check (the file is the server's own, beside the log it is rebuilt from). */
#include "upload.h"

#include <errno.h>
#include <fcntl.h>
#include <nettle/umac.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int api_upload_id_read(const json_t *params, api_path *p, const char **id, api_error *err)
{
	if (api_get_string(params, "upload", NULL, API_MAX_UPLOAD_ID_CHARS, p, id, err) != 0)
		return -1;
	/* The id names a file in the uploads directory: no separators, no leading dot. */
	const char *s = *id;
	int ok = s[0] != '\0' && s[0] != '.';
	for (const char *q = s; *q && ok; q++)
		ok = (*q >= 'a' && *q <= 'z') || (*q >= 'A' && *q <= 'Z') || (*q >= '0' && *q <= '9') ||
		     *q == '-' || *q == '_' || *q == '.';
	if (!ok) {
		api_error_set(err, 422, "invalid_value", "params.upload",
			      "params.upload must be an upload id (letters, digits, '-', '_', '.')");
		return -1;
	}
	return 0;
}

void api_upload_missing(api_error *err, const char *id)
{
	api_error_set(err, 422, "invalid_value", "params.upload",
		      "params.upload: no uploaded log has the id \"%s\" (no such upload, or it cannot be "
		      "read); POST the log to /api/v1/uploads and give the id it answers",
		      id ? id : "");
}

int api_upload_file(const char *uploads_dir, const char *id, char *file, size_t n, api_error *err)
{
	struct stat sb;
	int w = snprintf(file, n, "%s/%s", uploads_dir ? uploads_dir : "", id ? id : "");
	if (!uploads_dir || !id || w < 0 || (size_t)w >= n) {
		api_error_set(err, 500, "engine_error", "",
			      "the uploads folder's path is too long (or not given)");
		return -1;
	}
	/* a column file or a part file beside the logs is not a log */
	size_t nid = id ? strlen(id) : 0, ns = strlen(API_COLS_SUFFIX);
	int derived = (nid > ns && strcmp(id + nid - ns, API_COLS_SUFFIX) == 0) ||
		      (id && strstr(id, API_COLS_SUFFIX ".tmp-"));
	if (derived || stat(file, &sb) != 0 || !S_ISREG(sb.st_mode)) {
		api_upload_missing(err, id);
		return -1;
	}
	return 0;
}

/* ---- The column store ------------------------------------------------------------------ */
#define COLS_MAGIC "DDCOLS1\n"
#define COLS_ORDER 0x01020304u
#define COLS_HEADER_BYTES 160

typedef struct {
	char magic[8];
	uint32_t order; /* COLS_ORDER as written */
	uint32_t ncols;
	uint64_t nrows;
	uint64_t block_rows;
	uint32_t format; /* api_log_format */
	uint32_t has_null;
	double null_value;
	char id[64];	       /* the upload id (the log's file name), NUL-padded, cut at 64 */
	uint8_t meta_check[8]; /* UMAC-64 of the column names and units alone */
	uint8_t check[8];      /* UMAC-64 of every byte after the header */
	uint64_t log_size;     /* the log it was made from: a log replaced under the same name */
	int64_t log_mtime_ns;  /* (not an upload: those are named by their content) is re-read */
	uint8_t pad[16];
} col_header;
_Static_assert(sizeof(col_header) == COLS_HEADER_BYTES, "the column header is 160 bytes");

/* The fixed key and nonce of the check (any 16 bytes do: it detects accidents). */
static void cols_mac_init(struct umac64_ctx *m)
{
	static const uint8_t key[UMAC_KEY_SIZE] = "drilldyn-cols-01";
	static const uint8_t nonce[8] = {0};
	umac64_set_key(m, key);
	umac64_set_nonce(m, sizeof nonce, nonce);
}

/* The check of the names and units alone: a damaged name is told from a name not in the log
 * before the columns are mapped (a job naming a column that is not there is refused without
 * reading the data). */
static void cols_meta_check(const api_log_column *cols, int ncols, uint8_t out[8])
{
	struct umac64_ctx m;
	cols_mac_init(&m);
	umac64_update(&m, (size_t)ncols * sizeof *cols, (const uint8_t *)cols);
	umac64_digest(&m, 8, out);
}

/* The id a column file records: the last component of the log's path. */
static const char *cols_id_of(const char *file)
{
	const char *slash = strrchr(file, '/');
	return slash ? slash + 1 : file;
}

static int write_all(int fd, const void *p, size_t n)
{
	const char *b = p;
	while (n > 0) {
		ssize_t w = write(fd, b, n);
		if (w < 0 && errno == EINTR)
			continue;
		if (w <= 0)
			return -1;
		b += w;
		n -= (size_t)w;
	}
	return 0;
}

static int pread_all(int fd, void *p, size_t n, off_t off)
{
	char *b = p;
	while (n > 0) {
		ssize_t r = pread(fd, b, n, off);
		if (r < 0 && errno == EINTR)
			continue;
		if (r <= 0)
			return -1;
		b += r;
		n -= (size_t)r;
		off += r;
	}
	return 0;
}

typedef struct {
	int fd;
	int ncols;
	size_t block_rows, in_block;
	double *block; /* ncols x block_rows, column after column */
	struct umac64_ctx mac;
	int failed;
} col_writer;

static int cols_io_error(api_error *err, const char *what)
{
	api_error_set(err, 500, "io_error", "", "the upload's column store cannot be %s: %s", what,
		      strerror(errno ? errno : EIO));
	return -1;
}

/* The rows of a partial block moved together (column j at j * in_block), then written. */
static int cols_flush(col_writer *w, api_error *err)
{
	size_t n = w->in_block;
	if (n == 0)
		return 0;
	if (n < w->block_rows)
		for (int j = 1; j < w->ncols; j++)
			memmove(w->block + (size_t)j * n, w->block + (size_t)j * w->block_rows,
				n * sizeof(double));
	size_t bytes = (size_t)w->ncols * n * sizeof(double);
	umac64_update(&w->mac, bytes, (const uint8_t *)w->block);
	if (write_all(w->fd, w->block, bytes) != 0)
		return cols_io_error(err, "written");
	w->in_block = 0;
	return 0;
}

/* api_log_row_fn: the first row writes the column names and units, then rows fill blocks. */
static int cols_row(void *arg, const api_log_info *info, const double *row, api_error *err)
{
	col_writer *w = arg;
	if (!w->block) {
		w->ncols = info->ncolumns;
		w->block_rows = API_COLS_BLOCK_BYTES / (sizeof(double) * (size_t)w->ncols);
		if (w->block_rows < 1)
			w->block_rows = 1;
		if (!(w->block = malloc((size_t)w->ncols * w->block_rows * sizeof(double)))) {
			api_error_set(err, 500, "out_of_memory", "", "out of memory writing the column store");
			return -1;
		}
		size_t meta = (size_t)w->ncols * sizeof(api_log_column);
		umac64_update(&w->mac, meta, (const uint8_t *)info->columns);
		if (write_all(w->fd, info->columns, meta) != 0)
			return cols_io_error(err, "written");
	}
	for (int j = 0; j < w->ncols; j++)
		w->block[(size_t)j * w->block_rows + w->in_block] = row[j];
	if (++w->in_block == w->block_rows)
		return cols_flush(w, err);
	return 0;
}

/* The size and modification time of the log at path (0 and 0 when it cannot be read). */
static void cols_log_stamp(const char *path, uint64_t *size, int64_t *mtime_ns)
{
	struct stat sb;
	*size = 0;
	*mtime_ns = 0;
	if (path && stat(path, &sb) == 0) {
		*size = (uint64_t)sb.st_size;
		*mtime_ns = (int64_t)sb.st_mtim.tv_sec * 1000000000 + sb.st_mtim.tv_nsec;
	}
}

int api_upload_columns_build(FILE *log, size_t size_hint, const char *id, const char *log_path, int out_fd,
			     char **info_json, api_error *err)
{
	col_writer w;
	api_log_info info;
	col_header h;
	int result = -1;
	memset(&w, 0, sizeof w);
	memset(&info, 0, sizeof info);
	*info_json = NULL;
	cols_mac_init(&w.mac);
	w.fd = out_fd;
	static const char zero[COLS_HEADER_BYTES];
	if (ftruncate(w.fd, 0) != 0 || lseek(w.fd, 0, SEEK_SET) != 0 || write_all(w.fd, zero, sizeof zero) != 0) {
		if (log)
			fclose(log);
		cols_io_error(err, "written");
		goto out;
	}
	if (api_log_scan_stream(log, size_hint, cols_row, &w, &info, err) != 0 || cols_flush(&w, err) != 0)
		goto out;
	memset(&h, 0, sizeof h);
	memcpy(h.magic, COLS_MAGIC, sizeof h.magic);
	h.order = COLS_ORDER;
	h.ncols = (uint32_t)info.ncolumns;
	h.nrows = info.rows;
	h.block_rows = w.block_rows;
	h.format = (uint32_t)info.format;
	h.has_null = (uint32_t)info.has_null;
	h.null_value = info.null_value;
	strncpy(h.id, id ? id : "", sizeof h.id);
	umac64_digest(&w.mac, sizeof h.check, h.check);
	cols_meta_check(info.columns, info.ncolumns, h.meta_check);
	cols_log_stamp(log_path, &h.log_size, &h.log_mtime_ns);
	if (pwrite(w.fd, &h, sizeof h, 0) != (ssize_t)sizeof h) {
		cols_io_error(err, "written");
		goto out;
	}
	result = api_log_info_json(&info, info_json, err);
out:
	free(w.block);
	api_log_info_free(&info);
	return result;
}

/* Opens file.cols and checks its header against the log's id and the file's size: fd >= 0
 * with *h and info (names, units, rows; caller frees info) filled; -1 when missing or not
 * valid (the caller rebuilds it). */
static int cols_open(const char *cols, const char *file, col_header *h, api_log_info *info)
{
	struct stat sb;
	uint64_t log_size;
	int64_t log_mtime;
	const char *id = cols_id_of(file);
	cols_log_stamp(file, &log_size, &log_mtime);
	int fd = open(cols, O_RDONLY | O_CLOEXEC);
	memset(info, 0, sizeof *info);
	if (fd < 0)
		return -1;
	if (fstat(fd, &sb) != 0 || pread_all(fd, h, sizeof *h, 0) != 0 ||
	    memcmp(h->magic, COLS_MAGIC, sizeof h->magic) != 0 || h->order != COLS_ORDER ||
	    h->ncols < 1 || h->ncols > API_LOG_MAX_COLUMNS || h->block_rows < 1 || h->nrows < 1 ||
	    h->nrows > (uint64_t)1 << 40 || strncmp(h->id, id, sizeof h->id) != 0 ||
	    h->log_size != log_size || h->log_mtime_ns != log_mtime)
		goto bad;
	uint64_t want = COLS_HEADER_BYTES + (uint64_t)h->ncols * sizeof(api_log_column) +
			h->nrows * h->ncols * sizeof(double);
	if ((uint64_t)sb.st_size != want)
		goto bad;
	if (!(info->columns = malloc(h->ncols * sizeof(api_log_column))) ||
	    pread_all(fd, info->columns, h->ncols * sizeof(api_log_column), COLS_HEADER_BYTES) != 0)
		goto bad;
	uint8_t meta[8];
	cols_meta_check(info->columns, (int)h->ncols, meta);
	if (memcmp(meta, h->meta_check, sizeof meta) != 0)
		goto bad;
	for (uint32_t j = 0; j < h->ncols; j++)
		if (!memchr(info->columns[j].name, '\0', sizeof info->columns[j].name) ||
		    !memchr(info->columns[j].unit, '\0', sizeof info->columns[j].unit))
			goto bad;
	info->format = h->format == API_LOG_LAS ? API_LOG_LAS : API_LOG_CSV;
	info->ncolumns = (int)h->ncols;
	info->rows = (size_t)h->nrows;
	info->has_null = h->has_null != 0;
	info->null_value = h->null_value;
	return fd;
bad:
	api_log_info_free(info);
	close(fd);
	return -1;
}

/* Rebuilds file.cols from the log file (a temporary name, then rename). 0, or -1 with err:
 * the log's own 422, or 500 io_error (no log: the caller's missing-upload message). */
static int cols_rebuild(const char *file, const char *cols, api_error *err)
{
	char tmp[4200];
	static unsigned counter;
	char *info = NULL;
	int w = snprintf(tmp, sizeof tmp, "%s.tmp-%ld-%u", cols, (long)getpid(), counter++);
	if (w < 0 || (size_t)w >= sizeof tmp) {
		api_error_set(err, 500, "engine_error", "", "the uploads folder's path is too long");
		return -1;
	}
	FILE *f = fopen(file, "rb");
	if (!f) {
		api_error_set(err, 500, "io_error", "", "the log cannot be opened: %s", strerror(errno));
		return -1;
	}
	int fd = open(tmp, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
	if (fd < 0) {
		fclose(f);
		return cols_io_error(err, "created");
	}
	int rc = api_upload_columns_build(f, 0, cols_id_of(file), file, fd, &info, err);
	if (close(fd) != 0 && rc == 0)
		rc = cols_io_error(err, "written");
	free(info);
	if (rc != 0) {
		unlink(tmp);
		return -1;
	}
	if (rename(tmp, cols) != 0) {
		unlink(tmp);
		return cols_io_error(err, "renamed");
	}
	return 0;
}

/* One read of the column file: 0 done; 1 the file is missing, not valid or fails its check
 * (nothing kept: rebuild and retry); -1 a request error in err. */
static int cols_read(const char *file, const char *cols, int ncols, const char *const *names,
		     const char *const *paths, size_t max_rows, size_t head_rows, double **data,
		     size_t *nrows, api_log_info *info, api_error *err)
{
	col_header h;
	api_log_info ci;
	int slot[API_LOG_MAX_COLUMNS];
	double *block = NULL;
	int result = -1;
	int fd = cols_open(cols, file, &h, &ci);
	if (fd < 0)
		return 1;
	if (api_log_map_columns(&ci, ncols, names, paths, slot, err) != 0)
		goto out;
	size_t rows = ci.rows, cap = max_rows ? max_rows : API_LOG_MAX_ROWS;
	if (cap > API_LOG_MAX_VALUES / (size_t)ncols)
		cap = API_LOG_MAX_VALUES / (size_t)ncols;
	if (head_rows && rows > head_rows)
		rows = head_rows;
	else if (rows > cap) {
		api_error_set(err, 422, "limit_exceeded", "",
			      "the log has %zu rows; at most %zu are read", ci.rows, cap);
		goto out;
	}
	for (int i = 0; i < ncols; i++)
		if (!(data[i] = malloc((rows ? rows : 1) * sizeof(double)))) {
			api_error_set(err, 500, "out_of_memory", "", "out of memory reading the log");
			goto out;
		}
	size_t br = (size_t)h.block_rows, nc = (size_t)h.ncols;
	if (!(block = malloc(nc * br * sizeof(double)))) {
		api_error_set(err, 500, "out_of_memory", "", "out of memory reading the log");
		goto out;
	}
	struct umac64_ctx mac;
	cols_mac_init(&mac);
	umac64_update(&mac, nc * sizeof(api_log_column), (const uint8_t *)ci.columns);
	off_t off = (off_t)(COLS_HEADER_BYTES + nc * sizeof(api_log_column));
	/* a full read checks every byte; a head read only the blocks it needs */
	size_t upto = head_rows ? rows : ci.rows;
	for (size_t r0 = 0; r0 < upto; r0 += br) {
		size_t n = ci.rows - r0 < br ? ci.rows - r0 : br;
		size_t bytes = nc * n * sizeof(double);
		if (pread_all(fd, block, bytes, off) != 0) {
			result = 1;
			goto out;
		}
		off += (off_t)bytes;
		if (!head_rows)
			umac64_update(&mac, bytes, (const uint8_t *)block);
		size_t keep = r0 + n > rows ? (r0 < rows ? rows - r0 : 0) : n;
		for (size_t j = 0; j < nc; j++)
			if (slot[j] >= 0 && keep)
				memcpy(data[slot[j]] + r0, block + j * n, keep * sizeof(double));
	}
	if (!head_rows) {
		uint8_t check[8];
		umac64_digest(&mac, sizeof check, check);
		if (memcmp(check, h.check, sizeof check) != 0) {
			result = 1;
			goto out;
		}
	}
	if (ci.has_null)
		for (size_t j = 0; j < nc; j++)
			for (size_t r = 0; slot[j] >= 0 && r < rows; r++)
				if (data[slot[j]][r] == ci.null_value) {
					/* rows counts data rows, not lines: name the row and column */
					api_error_set(err, 422, "invalid_log", "",
						      "data row %zu, column %zu (%s): null value %g; the "
						      "channel must be complete",
						      r + 1, j + 1, ci.columns[j].name, ci.null_value);
					goto out;
				}
	*nrows = rows;
	if (info) {
		*info = ci;
		info->rows = rows;
		memset(&ci, 0, sizeof ci);
	}
	result = 0;
out:
	if (result != 0)
		for (int i = 0; i < ncols; i++) {
			free(data[i]);
			data[i] = NULL;
		}
	free(block);
	api_log_info_free(&ci);
	close(fd);
	return result;
}

int api_upload_read_columns(const char *file, int ncols, const char *const *names, const char *const *paths,
			    size_t max_rows, size_t head_rows, double **data, size_t *nrows, api_log_info *info,
			    api_error *err)
{
	char cols[4200];
	int result = -1;
	*nrows = 0;
	if (info)
		memset(info, 0, sizeof *info);
	for (int i = 0; i < ncols && i < API_LOG_MAX_READ_COLUMNS; i++)
		data[i] = NULL;
	if (ncols < 1 || ncols > API_LOG_MAX_READ_COLUMNS) {
		api_error_set(err, 422, "limit_exceeded", "",
			      "between 1 and %d channels are read from a log (%d asked)",
			      API_LOG_MAX_READ_COLUMNS, ncols);
		return -1;
	}
	int w = snprintf(cols, sizeof cols, "%s%s", file, API_COLS_SUFFIX);
	if (w < 0 || (size_t)w >= sizeof cols) {
		api_error_set(err, 500, "engine_error", "", "the uploads folder's path is too long");
		return -1;
	}
	/* at most one rebuild: a column file that fails again right after it was written is a
	 * disk that does not keep what it is given */
	for (int attempt = 0; attempt < 2; attempt++) {
		result = cols_read(file, cols, ncols, names, paths, max_rows, head_rows, data, nrows,
				   info, err);
		if (result != 1)
			break;
		if (attempt == 1 || cols_rebuild(file, cols, err) != 0) {
			if (attempt == 1)
				api_error_set(err, 500, "io_error", "",
					      "the upload's column store fails its check after a rebuild");
			result = -1;
			break;
		}
	}
	return result;
}
