/* bench/bench_columns.c: a job's read of its channels from the column store (api/upload.c)
 * against the text parse it replaces (api_log_read_columns), same log, same run (issue 18).
 * Writes a 10^6-row, 9-column CSV log (time and 8 contact sensors, as bench_whirlid_http.py's)
 * to a temporary folder, builds its column file once (what an upload does), then times each
 * read (best of 3, CPU seconds of this process) and prints the ratio. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "api.h"
#include "upload.h"

#define ROWS 1000000
#define COLS 9

static double cpu_s(void)
{
	struct timespec t;
	clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
	return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int main(void)
{
	char dir[] = "/tmp/drilldyn-bench-cols-XXXXXX", log[256], cols[300];
	const char *names[COLS] = {"time", "cs1", "cs2", "cs3", "cs4", "cs5", "cs6", "cs7", "cs8"};
	double *data[COLS];
	size_t nrows = 0;
	api_error err;
	char *info = NULL;
	if (!mkdtemp(dir))
		return 1;
	snprintf(log, sizeof log, "%s/log", dir);
	snprintf(cols, sizeof cols, "%s%s", log, API_UPLOAD_COLS_SUFFIX);
	FILE *f = fopen(log, "w");
	if (!f)
		return 1;
	fprintf(f, "time,cs1,cs2,cs3,cs4,cs5,cs6,cs7,cs8\n");
	for (int i = 0; i < ROWS; i++) {
		fprintf(f, "%.6f", i * 1e-3);
		for (int j = 1; j < COLS; j++)
			fprintf(f, ",%.6g", 0.8 + 400.0 * (0.004 + 0.0021 * ((i * 7 + j * 131) % 997) / 997.0));
		fputc('\n', f);
	}
	long bytes = ftell(f);
	fclose(f);
	FILE *lf = fopen(log, "rb");
	FILE *cf = fopen(cols, "w+");
	double t0 = cpu_s();
	int rc = api_upload_columns_build(lf, 0, "log", log, fileno(cf), &info, &err);
	double t_build = cpu_s() - t0;
	fclose(cf);
	free(info);
	if (rc != 0) {
		printf("bench_columns: build failed: %s\n", err.message);
		return 1;
	}
	double best_text = 1e9, best_cols = 1e9;
	for (int rep = 0; rep < 3; rep++) {
		t0 = cpu_s();
		if (api_log_read_columns(log, COLS, names, NULL, 0, data, &nrows, NULL, &err) != 0)
			return 1;
		double dt = cpu_s() - t0;
		best_text = dt < best_text ? dt : best_text;
		for (int j = 0; j < COLS; j++)
			free(data[j]);
		t0 = cpu_s();
		if (api_upload_read_columns(log, COLS, names, NULL, 0, 0, data, &nrows, NULL, &err) != 0)
			return 1;
		dt = cpu_s() - t0;
		best_cols = dt < best_cols ? dt : best_cols;
		for (int j = 0; j < COLS; j++)
			free(data[j]);
	}
	printf("job read of %d channels x %zu rows (%.1f MB CSV), CPU s, best of 3:\n", COLS, nrows, bytes / 1e6);
	printf("  column store (checked, UMAC)  %.3f s\n", best_cols);
	printf("  text parse (baseline)         %.3f s   ratio text / columns %.1fx\n", best_text,
	       best_text / best_cols);
	printf("  column store build (once, at upload, with the check): %.3f s\n", t_build);
	unlink(cols);
	unlink(log);
	rmdir(dir);
	return 0;
}
