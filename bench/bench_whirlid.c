/* bench/bench_whirlid.c: end-to-end whirl identification from CSV logs: a 10^6-sample
 * 3-channel accelerometer log and a 10^6-sample 8-sensor contact log (raw outputs through a
 * calibration) are written to /tmp, then parsed (api/logfile.c) and identified (engine/
 * whirlid.c). Prints the parse / analysis split against a baseline measured in the same run
 * (reading the same bytes and counting lines, the floor any parser pays). Target: < 1 s each.
 * Wall and CPU seconds are both printed: on a shared machine the CPU time is the figure to
 * compare (the work is single-threaded). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "logfile.h"
#include "whirlid.h"

#define N      1000000
#define FS     1000.0
#define TWO_PI (2.0 * M_PI)

static uint64_t rng = 88172645463325252ULL;
static double gauss(void)
{
	double u[2];
	for (int k = 0; k < 2; k++) {
		rng ^= rng << 13;
		rng ^= rng >> 7;
		rng ^= rng << 17;
		u[k] = ((double)(rng >> 11) + 0.5) / 9007199254740992.0;
	}
	return sqrt(-2 * log(u[0])) * cos(TWO_PI * u[1]);
}

/* Backward whirl of sec. 7.5 test 2: 470 rpm, omega - Omega = 18.5 Hz, Delta R = 4.5 mm. */
static const double rot = 470.0 / 60.0, whirl = 470.0 / 60.0 - 18.5, dR = 0.0045;
static const double R1 = 0.1, Rb = 0.1, Rh = 0.1045;
static const double sens_deg[8] = {0, 41, 87, 133, 182, 229, 274, 318};

static double calib(double d)
{
	return 5.0 * exp(-d / 0.002) + 0.2;
}

static void write_logs(const char *acc, const char *con)
{
	FILE *fa = fopen(acc, "w"), *fc = fopen(con, "w");
	fputs("time,ax1,ax2,ay\n", fa);
	fputs("time,cs1,cs2,cs3,cs4,cs5,cs6,cs7,cs8\n", fc);
	double w = TWO_PI * rot, W = TWO_PI * whirl;
	for (int i = 0; i < N; i++) {
		double t = i / FS, psi = (w - W) * t, A = dR * W * W;
		/* eq. 7.17 */
		fprintf(fa, "%.6f,%.6g,%.6g,%.6g\n", t, -A * cos(psi) - R1 * w * w + 2 * gauss(),
			-A * cos(psi) + R1 * w * w + 2 * gauss(), A * sin(psi) + 2 * gauss());
		fprintf(fc, "%.6f", t);
		double bx = dR * cos(W * t), by = dR * sin(W * t);
		for (int k = 0; k < 8; k++) {
			double a = sens_deg[k] * M_PI / 180 + w * t, bu = bx * cos(a) + by * sin(a);
			double d = -bu + sqrt(bu * bu + Rh * Rh - dR * dR) - Rb;
			fprintf(fc, ",%.6g", calib(d) + 0.002 * gauss());
		}
		fputc('\n', fc);
	}
	fclose(fa);
	fclose(fc);
}

static double cpu_now(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Seconds of wall (w) and CPU (c) time. */
typedef struct {
	double w, c;
} span;

static span since(span t0)
{
	span s = {eng_now() - t0.w, cpu_now() - t0.c};
	return s;
}

static span start(void)
{
	span s = {eng_now(), cpu_now()};
	return s;
}

/* The baseline: read the file in 64 KiB blocks and count its lines. */
static span baseline(const char *path)
{
	span t0 = start();
	FILE *f = fopen(path, "rb");
	static char buf[65536];
	size_t n, lines = 0;
	while ((n = fread(buf, 1, sizeof buf, f)) > 0)
		for (char *p = buf; (p = memchr(p, '\n', (size_t)(buf + n - p))); p++)
			lines++;
	fclose(f);
	span t = since(t0);
	if (lines != N + 1)
		fprintf(stderr, "baseline: %zu lines\n", lines);
	return t;
}

static void report(const char *what, span tb, span tp, span ta, const char *res)
{
	printf("%s:                     wall s    cpu s\n", what);
	printf("  baseline (read + count lines): %8.3f %8.3f\n", tb.w, tb.c);
	printf("  parse (api_log_read_columns) : %8.3f %8.3f  (%.1fx baseline cpu)\n", tp.w, tp.c,
	       tp.c / fmax(tb.c, 1e-6));
	printf("  identify (engine)            : %8.3f %8.3f\n", ta.w, ta.c);
	printf("  total                        : %8.3f %8.3f  (target < 1 s) %s\n", tp.w + ta.w, tp.c + ta.c,
	       tp.c + ta.c < 1.0 ? "ok" : "SLOW");
	printf("  %s\n", res);
}

int main(void)
{
	char acc[64], con[64];
	snprintf(acc, sizeof acc, "/tmp/bench_whirlid_acc_%d.csv", (int)getpid());
	snprintf(con, sizeof con, "/tmp/bench_whirlid_con_%d.csv", (int)getpid());
	write_logs(acc, con);
	api_error err;
	char why[ENG_WHIRLID_REASON];
	int status = 0;

	/* Accelerometers */
	span tb = baseline(acc);
	const char *an[4] = {"time", "ax1", "ax2", "ay"};
	double *ad[4];
	size_t n = 0;
	span t0 = start();
	if (api_log_read_columns(acc, 4, an, NULL, 0, ad, &n, NULL, &err)) {
		fprintf(stderr, "accelerometer log: %s\n", err.message);
		return 1;
	}
	span tp = since(t0);
	eng_whirlid_accel a = {.n = n,
			       .time = ad[0],
			       .ax1 = ad[1],
			       .ax2 = ad[2],
			       .ay = ad[3],
			       .accelerometer_radius = R1,
			       .lowpass_hz = 50};
	eng_whirlid_result *r = NULL;
	t0 = start();
	int rc = eng_whirlid_accelerometers(&a, NULL, NULL, &r, why, sizeof why);
	span ta = since(t0);
	char res[ENG_WHIRLID_REASON + 64];
	if (rc == ENG_OK)
		snprintf(res, sizeof res, "rotation %.4f Hz, whirl %.4f Hz, radius %.3f mm, %s",
			 r->whole.rotation_speed_hz, r->whole.whirl_speed_hz, 1e3 * r->whole.whirl_radius_m,
			 eng_whirl_regime_name(r->whole.regime));
	else {
		snprintf(res, sizeof res, "failed: %s", why);
		status = 1;
	}
	report("identify.whirl accelerometers, 10^6 samples x 3 channels", tb, tp, ta, res);
	eng_whirlid_result_free(r);
	for (int i = 0; i < 4; i++)
		free(ad[i]);

	/* Contact sensors */
	tb = baseline(con);
	const char *cn[9] = {"time", "cs1", "cs2", "cs3", "cs4", "cs5", "cs6", "cs7", "cs8"};
	double *cd[9];
	t0 = start();
	if (api_log_read_columns(con, 9, cn, NULL, 0, cd, &n, NULL, &err)) {
		fprintf(stderr, "contact log: %s\n", err.message);
		return 1;
	}
	tp = since(t0);
	double ang[8], co[31], cdist[31];
	for (int k = 0; k < 8; k++)
		ang[k] = sens_deg[k] * M_PI / 180;
	for (int i = 0; i < 31; i++) {
		cdist[i] = 0.015 * i / 30;
		co[i] = calib(cdist[i]);
	}
	eng_whirlid_contact c = {.n = n,
				 .time = cd[0],
				 .nsensors = 8,
				 .sensor = (const double *const *)(cd + 1),
				 .angle = ang,
				 .bit_radius = Rb,
				 .ncalibration = 31,
				 .cal_output = co,
				 .cal_distance = cdist,
				 .rotation_speed_hz = rot};
	t0 = start();
	rc = eng_whirlid_contact_sensors(&c, NULL, NULL, &r, why, sizeof why);
	ta = since(t0);
	if (rc == ENG_OK)
		snprintf(res, sizeof res, "whirl %.4f Hz, radius %.3f mm, hole %.2f mm, %s",
			 r->whole.whirl_speed_hz, 1e3 * r->whole.whirl_radius_m, 1e3 * r->whole.hole_radius_m,
			 eng_whirl_regime_name(r->whole.regime));
	else {
		snprintf(res, sizeof res, "failed: %s", why);
		status = 1;
	}
	report("identify.whirl contact_sensors, 10^6 samples x 8 sensors", tb, tp, ta, res);
	eng_whirlid_result_free(r);
	for (int i = 0; i < 9; i++)
		free(cd[i]);
	unlink(acc);
	unlink(con);
	return status;
}
