/* tests/engine/test_spectrum.c: Welch's method of engine/spectrum.c against closed forms: the
 * level of white noise, the power of a sinusoid, the one-sided spectrum of a complex signal's
 * real part against that of the real signal alone, segment lengths and bad arguments. */
#include <complex.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#include "check.h"
#include "spectrum.h"

#define TWO_PI (2.0 * M_PI)
#define FS     1250.0 /* Hz */

static uint64_t rng = 0x9e3779b97f4a7c15ull;

/* Uniform in (0, 1) (xorshift64*). */
static double urand(void)
{
	rng ^= rng >> 12;
	rng ^= rng << 25;
	rng ^= rng >> 27;
	return ((double)((rng * 2685821657736338717ull) >> 11) + 0.5) / 9007199254740992.0;
}

/* Standard normal (Box-Muller). */
static double grand(void)
{
	return sqrt(-2.0 * log(urand())) * cos(TWO_PI * urand());
}

/* Welch's estimate of a real signal through the real-segment path, as the contact-sensor
 * method streams it: psd[0..L/2] (zeroed here). */
static int welch_real(const double *x, size_t n, size_t L, double *psd)
{
	eng_welch *w = NULL;
	size_t nseg = eng_welch_segments(n, L);
	int rc = eng_welch_alloc(L, FS, nseg, 0, &w);
	for (size_t k = 0; k <= L / 2; k++)
		psd[k] = 0;
	for (size_t s = 0; s < nseg && rc == ENG_OK; s++)
		rc = eng_welch_add_real(w, x + s * (L / 2), psd);
	eng_welch_free(w);
	return rc;
}

/* White noise of standard deviation sigma: the one-sided level is 2 sigma^2 / fs. With 2^17
 * samples in 1023 half-overlapping Hann segments of 256, one bin's estimate has a relative
 * standard deviation of about 1 / sqrt(1023 / 1.06) = 3.2 % (Welch's overlap correction for
 * Hann at 50 %), the mean over the 126 bins 2 .. 127 about 0.3 % (plus 0.4 % from the sample
 * variance of 2^17 draws): tolerances 2 % for the mean (> 4 sigma) and 20 % for every bin
 * (> 6 sigma; the worst of 126 is ~3 sigma). Bin 1 is lower by a closed form: removing each
 * segment's mean m takes m W_1 out of it (W the window's DFT, |W_1| = L / 4), which lowers
 * E|X_1|^2 = sigma^2 sum w^2 = sigma^2 3 L / 8 by |W_1|^2 sigma^2 / L = sigma^2 L / 16: to 5/6
 * of the level (tolerance 12 %, ~4 sigma). Bin 0 likewise: |W_0| = L / 2 takes sigma^2 L / 4
 * out of sigma^2 3 L / 8, and the bin is counted once, not twice: 1/6 of the level (a real
 * periodogram has twice the relative variance, 4.4 %: tolerance 20 %). */
static void white_noise(void)
{
	enum { N = 1 << 17, L = 256 };
	static double x[N], psd[L / 2 + 1];
	double sigma = 0.0385;
	for (size_t i = 0; i < N; i++)
		x[i] = sigma * grand();
	int rc = welch_real(x, N, L, psd);
	CHECK(rc == ENG_OK, "white noise: Welch (rc %d)", rc);
	double level = 2 * sigma * sigma / FS, mean = 0, worst = 0;
	for (size_t k = 2; k < L / 2; k++) {
		mean += psd[k] / (L / 2 - 2);
		worst = fmax(worst, fabs(psd[k] / level - 1));
	}
	CHECK_REL(mean, level, 0.02, "white noise: mean one-sided level 2 sigma^2 / fs");
	CHECK(worst <= 0.20, "white noise: bins 2 .. L/2 - 1 within 20 %% of the level (worst %.3f)", worst);
	CHECK_REL(psd[1], level * 5 / 6, 0.12, "white noise: bin 1 at 5/6 of the level (the means removed)");
	CHECK_REL(psd[0], level / 6, 0.2, "white noise: bin 0 at 1/6 of the level (the means removed)");
}

/* A cos(2 pi f0 t + p) with f0 on bin k0 of segments of L: every segment holds whole periods,
 * so its mean is 0 and the Hann window puts the line in bins k0 - 1 .. k0 + 1 only (its DFT
 * has three non-zero terms); by Parseval the PSD then integrates over them to A^2 / 2 exactly
 * (1e-12 relative: rounding of 10^3 sums). The peak is bin k0, twice each neighbour
 * (|W(0)| / |W(1)| = 2, so a power ratio of 4). */
static void sinusoid(void)
{
	enum { N = 8000, L = 500, K0 = 37 };
	static double x[N], psd[L / 2 + 1];
	double A = 2.385, f0 = K0 * FS / L, df = FS / L;
	for (size_t i = 0; i < N; i++)
		x[i] = A * cos(TWO_PI * f0 * (double)i / FS + 0.7);
	int rc = welch_real(x, N, L, psd);
	CHECK(rc == ENG_OK, "sinusoid: Welch (rc %d)", rc);
	double lobe = (psd[K0 - 1] + psd[K0] + psd[K0 + 1]) * df, rest = 0;
	for (size_t k = 0; k <= L / 2; k++)
		if (k + 1 < K0 || k > K0 + 1)
			rest += psd[k] * df;
	CHECK_REL(lobe, A * A / 2, 1e-12, "sinusoid: power in the Hann main lobe is A^2 / 2");
	CHECK(rest <= 1e-20 * A * A, "sinusoid: no power outside the main lobe (%.1e)", rest);
	CHECK_REL(psd[K0] / psd[K0 + 1], 4.0, 1e-9, "sinusoid: peak over neighbour is |W0 / W1|^2 = 4");
}

/* The one-sided spectrum of x that eng_welch_complex takes from the FFT of x + i y equals the
 * real path's of x alone, and the two-sided one of x + i y integrates to the sum of the
 * variances of x and y as the one-sided ones do (the same segments: equal to 1e-12). */
static void complex_against_real(void)
{
	enum { N = 6000, L = 400 };
	static double x[N], y[N], p1[L / 2 + 1], pr[L / 2 + 1], py[L / 2 + 1], p2[L];
	for (size_t i = 0; i < N; i++) {
		x[i] = 0.3 + grand() + 0.5 * sin(0.05 * (double)i);
		y[i] = -1.1 + 0.7 * grand();
	}
	for (size_t k = 0; k <= L / 2; k++)
		p1[k] = 0;
	for (size_t k = 0; k < L; k++)
		p2[k] = 0;
	int rc = eng_welch_complex(x, y, N, L, FS, p1, p2);
	rc |= welch_real(x, N, L, pr);
	rc |= welch_real(y, N, L, py);
	CHECK(rc == ENG_OK, "complex and real Welch (rc %d)", rc);
	double worst = 0, s2 = 0, s1 = 0;
	for (size_t k = 0; k <= L / 2; k++) {
		worst = fmax(worst, fabs(p1[k] - pr[k]) / fmax(pr[k], 1e-300));
		s1 += pr[k] + py[k];
	}
	for (size_t k = 0; k < L; k++)
		s2 += p2[k];
	CHECK(worst <= 1e-9, "one-sided spectrum of Re(x + i y) = that of x (worst rel %.1e, tol 1e-9)",
	      worst);
	CHECK_REL(s2, s1, 1e-12, "two-sided power of x + i y = one-sided powers of x and y");
}

static void lengths_and_errors(void)
{
	CHECK(eng_welch_length(100000, 1000.0, 0.1) == 10000, "length: fs / resolution when fast (10^4)");
	CHECK(eng_welch_length(100000, 1000.0, 1000.0 / 7001) == 7200, "length: 7001 rounds up to 7200");
	CHECK(eng_welch_length(5001, 1000.0, 0.1) == 5000, "length: at most n, made even");
	CHECK(eng_welch_length(100, 10.0, 1.0) == 16, "length: at least 16");
	CHECK(eng_welch_segments(1000, 200) == 9, "segments: 1 + (n - L) / (L / 2)");
	eng_welch *w = (eng_welch *)&rng;
	CHECK(eng_welch_alloc(1, FS, 1, 0, &w) == ENG_EINVAL && !w, "alloc: L 1 is EINVAL");
	CHECK(eng_welch_alloc(64, 0.0, 1, 1, &w) == ENG_EINVAL && !w, "alloc: fs 0 is EINVAL");
	CHECK(eng_welch_alloc(64, FS, 0, 1, &w) == ENG_EINVAL && !w, "alloc: no segment is EINVAL");
	double x[64] = {0}, p1[33], p2[64];
	CHECK(eng_welch_complex(x, x, 63, 64, FS, p1, p2) == ENG_EINVAL, "whole signal: L > n is EINVAL");
	eng_welch_free(NULL);
}

int main(void)
{
	white_noise();
	sinusoid();
	complex_against_real();
	lengths_and_errors();
	return check_done();
}
