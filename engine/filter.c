/* engine/filter.c: Butterworth low-pass design (bilinear transform of the analog prototype)
 * and zero-phase forward-backward filtering with odd-reflection padding (see filter.h). */
#include "filter.h"

#include <complex.h>
#include <math.h>
#include <string.h>

int eng_butter_design(int order, double cutoff_hz, double sample_hz, eng_butter *f)
{
	if (!f || order < 1 || order > ENG_BUTTER_MAX_ORDER || !isfinite(cutoff_hz) || !isfinite(sample_hz) ||
	    sample_hz <= 0 || cutoff_hz <= 0 || cutoff_hz >= 0.5 * sample_hz)
		return ENG_EINVAL;
	memset(f, 0, sizeof *f);
	f->order = order;
	f->nsections = (order + 1) / 2;
	f->cutoff_hz = cutoff_hz;
	f->sample_hz = sample_hz;
	/* Pre-warped analog cutoff, so that the digital -3 dB point falls at cutoff_hz. */
	double fs2 = 2.0 * sample_hz;
	double wc = fs2 * tan(M_PI * cutoff_hz / sample_hz);
	int s = 0;
	for (int k = 0; k < order / 2; k++) {
		/* Analog prototype pole in the upper half of the left half-plane. */
		double ang = M_PI * (2.0 * k + order + 1) / (2.0 * order);
		eng_cplx p = wc * cexp(I * ang);
		eng_cplx z = (fs2 + p) / (fs2 - p); /* bilinear transform */
		double a1 = -2.0 * creal(z), a2 = creal(z * conj(z));
		double g = (1.0 + a1 + a2) / 4.0; /* unit DC gain with the double zero at z = -1 */
		f->b[s][0] = g;
		f->b[s][1] = 2.0 * g;
		f->b[s][2] = g;
		f->a[s][0] = a1;
		f->a[s][1] = a2;
		s++;
	}
	if (order % 2) {
		double zr = (fs2 - wc) / (fs2 + wc); /* the real pole -wc */
		double g = (1.0 - zr) / 2.0;
		f->b[s][0] = g;
		f->b[s][1] = g;
		f->b[s][2] = 0.0;
		f->a[s][0] = -zr;
		f->a[s][1] = 0.0;
	}
	return ENG_OK;
}

size_t eng_butter_padding(const eng_butter *f)
{
	return (size_t)ceil(3.0 * f->sample_hz / f->cutoff_hz);
}

double eng_butter_gain(const eng_butter *f, double freq_hz)
{
	eng_cplx zi = cexp(-I * 2.0 * M_PI * freq_hz / f->sample_hz);
	eng_cplx h = 1.0;
	for (int s = 0; s < f->nsections; s++)
		h *= (f->b[s][0] + f->b[s][1] * zi + f->b[s][2] * zi * zi) /
		     (1.0 + f->a[s][0] * zi + f->a[s][1] * zi * zi);
	return cabs(h);
}

/* One pass of the cascade over v[0..m-1] in place (transposed direct form II), each section
 * started in its steady state for a constant input equal to v[0] (unit DC gain: y = x). */
static void butter_pass(const eng_butter *f, double *v, size_t m)
{
	for (int s = 0; s < f->nsections; s++) {
		double b0 = f->b[s][0], b1 = f->b[s][1], b2 = f->b[s][2];
		double a1 = f->a[s][0], a2 = f->a[s][1];
		double x0 = v[0];
		double z2 = (b2 - a2) * x0, z1 = x0 - b0 * x0;
		for (size_t i = 0; i < m; i++) {
			double x = v[i];
			double y = b0 * x + z1;
			z1 = b1 * x - a1 * y + z2;
			z2 = b2 * x - a2 * y;
			v[i] = y;
		}
	}
}

static void reverse(double *v, size_t m)
{
	for (size_t i = 0, j = m - 1; i < j; i++, j--) {
		double t = v[i];
		v[i] = v[j];
		v[j] = t;
	}
}

int eng_butter_filtfilt(const eng_butter *f, size_t n, const double *x, double *y, double *work)
{
	if (!f || !x || !y || !work || f->nsections < 1)
		return ENG_EINVAL;
	size_t pad = eng_butter_padding(f);
	if (n <= 2 * pad)
		return ENG_EINVAL;
	size_t m = n + 2 * pad;
	/* Odd reflection about the end samples: 2 x[0] - x[pad - i], which continues the
	 * signal's value and slope so the padding adds no step. */
	for (size_t i = 0; i < pad; i++)
		work[i] = 2.0 * x[0] - x[pad - i];
	memcpy(work + pad, x, n * sizeof *x);
	for (size_t i = 0; i < pad; i++)
		work[pad + n + i] = 2.0 * x[n - 1] - x[n - 2 - i];
	butter_pass(f, work, m);
	reverse(work, m);
	butter_pass(f, work, m);
	reverse(work, m);
	memmove(y, work + pad, n * sizeof *y);
	return ENG_OK;
}
