/* tests/engine/test_orbit_spectrum.c: eng_whirlid_orbit_spectrum, the two-sided spectrum of a
 * whirl orbit x + i y that whirl.lumped and whirl.fem results carry. References are closed
 * forms: a circular orbit r e^{i 2 pi f0 t} puts its line at f0 with its sign (backward < 0),
 * and by Parseval the PSD integrates to the mean power |z|^2 = r^2 exactly (every segment
 * holds whole periods, so removing the mean changes nothing): 1e-9 relative covers rounding. */
#include <math.h>
#include <stdlib.h>

#include "check.h"
#include "whirlid.h"

#define TWO_PI (2.0 * M_PI)
#define N 2000
#define FS 100.0
#define RES 0.2 /* 500-point segments: 0.2 Hz bins, 5 s, whole periods of 3 and 7 Hz */

static void circle(double f0, double r, double *x, double *y)
{
	for (int i = 0; i < N; i++) {
		double t = i / FS;
		x[i] = r * cos(TWO_PI * f0 * t);
		y[i] = r * sin(TWO_PI * f0 * t);
	}
}

static void one_line(double f0, const char *name)
{
	static double x[N], y[N];
	double *f = NULL, *p = NULL, r = 0.006;
	size_t n = 0;
	circle(f0, r, x, y);
	int rc = eng_whirlid_orbit_spectrum(x, y, N, FS, RES, &f, &p, &n);
	CHECK(rc == ENG_OK && n == 500, "%s: spectrum of %zu points (rc %d)", name, n, rc);
	if (rc != ENG_OK) {
		return;
	}
	size_t k = 0;
	int ascending = 1;
	double power = 0;
	for (size_t j = 0; j < n; j++) {
		if (p[j] > p[k])
			k = j;
		if (j && !(f[j] > f[j - 1]))
			ascending = 0;
		power += p[j] * (FS / (double)n);
	}
	CHECK(ascending && f[0] > -FS / 2 && f[n - 1] <= FS / 2, "%s: frequencies ascend over (-fs/2, fs/2]", name);
	CHECK_ABS(f[k], f0, 1e-9, "peak frequency (signed)");
	CHECK_REL(power, r * r, 1e-9, "Parseval: integrated PSD is r^2");
	free(f);
	free(p);
}

int main(void)
{
	one_line(-3.0, "backward whirl at -3 Hz");
	one_line(7.0, "forward whirl at +7 Hz");

	static double x[N], y[N];
	double *f = NULL, *p = NULL;
	size_t n = 0;
	circle(1.0, 1.0, x, y);
	CHECK(eng_whirlid_orbit_spectrum(x, y, 15, FS, RES, &f, &p, &n) == ENG_EINVAL && !f && !p && n == 0,
	      "fewer than 16 samples: ENG_EINVAL, nothing allocated");
	CHECK(eng_whirlid_orbit_spectrum(x, y, N, 0.0, RES, &f, &p, &n) == ENG_EINVAL, "fs 0: ENG_EINVAL");
	CHECK(eng_whirlid_orbit_spectrum(x, y, N, FS, NAN, &f, &p, &n) == ENG_EINVAL, "resolution NaN: ENG_EINVAL");
	y[100] = NAN;
	CHECK(eng_whirlid_orbit_spectrum(x, y, N, FS, RES, &f, &p, &n) == ENG_EINVAL, "a NaN sample: ENG_EINVAL");
	return check_done();
}
