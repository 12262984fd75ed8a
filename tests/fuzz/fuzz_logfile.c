/* tests/fuzz/fuzz_logfile.c: libFuzzer target for the downhole-log parser (api/logfile.c) and,
 * behind it, whirl identification (engine/whirlid.c) on whatever the parser accepts.
 *
 * The parser reads paths (uploads are files), so each input is written to an in-memory file
 * (memfd) and named by /proc/self/fd/N: no disk traffic, nothing left behind. Per input:
 * api_log_inspect (the upload's check), then api_log_read_columns on the first columns the
 * scan found and on names that are absent (the error paths), then, when the log has at least
 * four columns, both identification methods on them (rejections are the expected outcome for
 * most inputs; a crash, a leak or undefined behaviour is a finding).
 * Build and run: tests/fuzz/run.sh BUILD SECONDS. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#include "api.h"
#include "logfile.h"
#include "whirlid.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static int memfd = -1;
static char path[64];

static void identify(size_t n, double **col, int ncols)
{
	eng_whirlid_result *r = NULL;
	char why[ENG_WHIRLID_REASON];
	eng_whirlid_options o = {0};
	o.trace_points = 64;
	/* A cutoff at a fifth of the sample rate the time column suggests: inside (0, Nyquist)
	 * for any uniform time base, so the filter and the rest run on fuzzed values. */
	double dt = n > 1 ? col[0][1] - col[0][0] : 1.0;
	double fs = dt > 0 && isfinite(dt) ? 1.0 / dt : 1.0;
	eng_whirlid_accel a = {.n = n,
			       .time = col[0],
			       .ax1 = col[1],
			       .ax2 = col[2],
			       .ay = col[3],
			       .accelerometer_radius = 0.1,
			       .lowpass_hz = fs / 5};
	if (eng_whirlid_accelerometers(&a, &o, NULL, &r, why, sizeof why) == ENG_OK)
		eng_whirlid_result_free(r);
	r = NULL;
	static const double ang[8] = {0, 0.81, 1.62, 2.43, 3.24, 4.05, 4.86, 5.67};
	static const double cal_out[3] = {0.0, 1.0, 4.0}, cal_d[3] = {0.0, 0.002, 0.005};
	int ns = ncols - 1 > 8 ? 8 : ncols - 1;
	eng_whirlid_contact c = {.n = n,
				 .time = col[0],
				 .nsensors = ns,
				 .sensor = (const double *const *)(col + 1),
				 .angle = ang,
				 .bit_radius = 0.1,
				 .rotation_speed_hz = 4.5};
	if (eng_whirlid_contact_sensors(&c, &o, NULL, &r, why, sizeof why) == ENG_OK)
		eng_whirlid_result_free(r);
	r = NULL;
	/* The calibrated path, and the rotation speed from the accelerometers (eq. 7.9). */
	c.ncalibration = 3;
	c.cal_output = cal_out;
	c.cal_distance = cal_d;
	c.rotation_speed_hz = 0;
	c.accel = &a;
	if (eng_whirlid_contact_sensors(&c, &o, NULL, &r, why, sizeof why) == ENG_OK)
		eng_whirlid_result_free(r);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	if (memfd < 0) {
		memfd = memfd_create("fuzz_logfile", 0);
		if (memfd < 0)
			abort();
		snprintf(path, sizeof path, "/proc/self/fd/%d", memfd);
	}
	if (ftruncate(memfd, 0) != 0 || pwrite(memfd, data, size, 0) != (ssize_t)size)
		abort();

	char *json = NULL;
	api_error err;
	memset(&err, 0, sizeof err);
	if (api_log_inspect(path, &json, &err) == 0)
		free(json);

	api_log_info info = {0};
	memset(&err, 0, sizeof err);
	if (api_log_scan(path, &info, &err) != 0)
		return 0;
	/* Up to 12 columns by name (as identify.whirl asks for them), plus one absent name. */
	enum { MAXC = 12 };
	const char *names[MAXC + 1], *paths[MAXC + 1] = {0};
	double *col[MAXC + 1] = {0};
	size_t nrows = 0;
	int nc = info.ncolumns < MAXC ? info.ncolumns : MAXC;
	for (int i = 0; i < nc; i++)
		names[i] = info.columns[i].name;
	names[nc] = "no-such-column";
	paths[nc] = "params.channels.ay";
	memset(&err, 0, sizeof err);
	if (api_log_read_columns(path, nc + 1, names, paths, 0, col, &nrows, NULL, &err) == 0)
		abort(); /* an absent column must be refused */
	for (int i = 0; i <= nc; i++)
		if (col[i])
			abort(); /* "On failure every data[i] is NULL" */
	if (nc > 0) {
		memset(&err, 0, sizeof err);
		if (api_log_read_columns(path, nc, names, paths, 0, col, &nrows, NULL, &err) == 0) {
			if (nrows != info.rows)
				abort(); /* the reader and the scan must agree on the rows */
			if (nc >= 4)
				identify(nrows, col, nc);
			for (int i = 0; i < nc; i++)
				free(col[i]);
		}
	}
	api_log_info_free(&info);
	return 0;
}
