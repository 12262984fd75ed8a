/* engine/spectrum.c: Welch power spectral densities (spectrum.h), the autospectra and orbit
 * spectra of the whirl identification (whirlid.c) and of the simulated orbits (api/util.c). */
#include "spectrum.h"

#include <complex.h>
#include <math.h>
#include <stdlib.h>

#include "fft.h"
#include "limits.h"

#define TWO_PI (2.0 * M_PI)

struct eng_welch {
	size_t L;
	double scale;	/* 1 / (fs sum w^2 nseg) */
	double *win;	/* the Hann window, L points */
	double *rseg;	/* real input: the windowed segment, L points */
	eng_cplx *seg;	/* complex input: the windowed segment, L points */
	eng_cplx *spec; /* its FFT: L / 2 + 1 (real) or L (complex) points */
};

size_t eng_welch_length(size_t n, double fs, double resolution_hz)
{
	double want = ceil(fs / resolution_hz);
	size_t L = want > (double)ENG_WELCH_MAX_SEGMENT ? ENG_WELCH_MAX_SEGMENT : (size_t)want;
	L = eng_fft_good_size(L < 16 ? 16 : L);
	if (L > n)
		L = n & ~(size_t)1;
	return L;
}

size_t eng_welch_segments(size_t n, size_t L)
{
	return 1 + (n - L) / (L / 2);
}

/* The periodic Hann window of L points into win; returns the sum of its squares. */
static double hann(size_t L, double *win)
{
	double wss = 0;
	for (size_t j = 0; j < L; j++) {
		win[j] = 0.5 - 0.5 * cos(TWO_PI * (double)j / (double)L);
		wss += win[j] * win[j];
	}
	return wss;
}

int eng_welch_alloc(size_t L, double fs, size_t nseg, int complex_input, eng_welch **out)
{
	int rc = ENG_EINVAL;
	eng_welch *w = NULL;
	*out = NULL;
	if (L < 2 || nseg < 1 || !(fs > 0) || !isfinite(fs))
		goto out;
	rc = ENG_ENOMEM;
	if (!(w = calloc(1, sizeof *w)))
		goto out;
	w->L = L;
	w->win = malloc(L * sizeof(double));
	if (complex_input) {
		w->seg = malloc(L * sizeof(eng_cplx));
		w->spec = malloc(L * sizeof(eng_cplx));
	} else {
		w->rseg = malloc(L * sizeof(double));
		w->spec = malloc((L / 2 + 1) * sizeof(eng_cplx));
	}
	if (!w->win || !w->spec || (complex_input ? !w->seg : !w->rseg))
		goto out;
	w->scale = 1.0 / (fs * hann(L, w->win) * (double)nseg);
	*out = w;
	w = NULL;
	rc = ENG_OK;
out:
	eng_welch_free(w);
	return rc;
}

void eng_welch_free(eng_welch *w)
{
	if (!w)
		return;
	free(w->win);
	free(w->rseg);
	free(w->seg);
	free(w->spec);
	free(w);
}

/* The weight of one-sided bin k of L: 1 for the mean and the Nyquist bin, 2 for the others
 * (each stands for itself and its negative frequency). */
static double one_sided(size_t k, size_t L)
{
	return k == 0 || 2 * k == L ? 1.0 : 2.0;
}

int eng_welch_add_real(eng_welch *w, const double *seg, double *psd)
{
	size_t L = w->L;
	double mx = 0;
	for (size_t j = 0; j < L; j++)
		mx += seg[j];
	mx /= (double)L;
	for (size_t j = 0; j < L; j++)
		w->rseg[j] = w->win[j] * (seg[j] - mx);
	int rc = eng_fft_r2c(L, w->rseg, w->spec);
	if (rc == ENG_OK)
		for (size_t k = 0; k <= L / 2; k++)
			psd[k] += one_sided(k, L) * w->scale * creal(w->spec[k] * conj(w->spec[k]));
	return rc;
}

int eng_welch_add_complex(eng_welch *w, const double *x, const double *y, double *psd, double *psd2)
{
	size_t L = w->L;
	double mx = 0, my = 0;
	for (size_t j = 0; j < L; j++) {
		mx += x[j];
		my += y[j];
	}
	mx /= (double)L;
	my /= (double)L;
	for (size_t j = 0; j < L; j++)
		w->seg[j] = w->win[j] * ((x[j] - mx) + I * (y[j] - my));
	int rc = eng_fft_c2c(L, -1, w->seg, w->spec);
	if (rc != ENG_OK)
		return rc;
	const eng_cplx *spec = w->spec;
	for (size_t k = 0; k < L; k++) {
		eng_cplx zk = spec[k];
		psd2[k] += w->scale * creal(zk * conj(zk));
		if (psd && k <= L / 2) {
			eng_cplx xk = 0.5 * (zk + conj(spec[(L - k) % L])); /* the FFT of the real part */
			psd[k] += one_sided(k, L) * w->scale * creal(xk * conj(xk));
		}
	}
	return ENG_OK;
}

int eng_welch_complex(const double *x, const double *y, size_t n, size_t L, double fs, double *psd,
		      double *psd2)
{
	eng_welch *w = NULL;
	if (L < 2 || L > n)
		return ENG_EINVAL;
	size_t hop = L / 2, nseg = eng_welch_segments(n, L);
	int rc = eng_welch_alloc(L, fs, nseg, 1, &w);
	for (size_t s = 0; s < nseg && rc == ENG_OK; s++)
		rc = eng_welch_add_complex(w, x + s * hop, y + s * hop, psd, psd2);
	eng_welch_free(w);
	return rc;
}

int eng_welch_orbit(const double *x, const double *y, size_t n, double fs, double resolution_hz,
		    double **frequency_hz, double **psd, size_t *nout)
{
	int rc = ENG_EINVAL;
	double *f = NULL, *p = NULL, *p2 = NULL;
	*frequency_hz = *psd = NULL;
	*nout = 0;
	if (!x || !y || n < 16 || !(fs > 0) || !isfinite(fs) || !(resolution_hz > 0) ||
	    !isfinite(resolution_hz))
		goto out;
	for (size_t i = 0; i < n; i++)
		if (!isfinite(x[i]) || !isfinite(y[i]))
			goto out;
	size_t L = eng_welch_length(n, fs, resolution_hz);
	rc = ENG_ENOMEM;
	f = malloc(L * sizeof *f);
	p = malloc(L * sizeof *p);
	p2 = calloc(L, sizeof *p2);
	if (!f || !p || !p2)
		goto out;
	if ((rc = eng_welch_complex(x, y, n, L, fs, NULL, p2)))
		goto out;
	/* ascending frequency: bins L/2 + 1 .. L - 1 are the negative ones */
	for (size_t j = 0; j < L; j++) {
		size_t k = (j + L / 2 + 1) % L;
		f[j] = (k <= L / 2 ? (double)k : (double)k - (double)L) * fs / (double)L;
		p[j] = p2[k];
	}
	*frequency_hz = f;
	*psd = p;
	*nout = L;
	f = p = NULL;
out:
	free(f);
	free(p);
	free(p2);
	return rc;
}
