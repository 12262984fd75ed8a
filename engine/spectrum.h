/* engine/spectrum.h: power spectral densities by Welch's method (averaged periodograms: Hann
 * windows, 50 % overlap, each segment's mean removed) of real signals and of complex ones x + i y.
 *
 * Scaling: a segment's periodogram is |FFT(w (x - mean))|^2 / (fs sum w^2), averaged over the
 * nseg segments, so a PSD integrates (sum times fs / L) to the signal's variance: white noise
 * of variance s^2 has the level s^2 / (fs / 2) one-sided, s^2 / fs two-sided. One-sided spectra
 * hold bins 0 .. L/2 (frequency k fs / L), every bin but 0 and L/2 doubled; two-sided ones bins
 * 0 .. L-1 in FFT order (bins above L/2 are the negative frequencies k - L).
 *
 * Ownership and threads: an eng_welch is a workspace (window, FFT buffers) that one thread uses
 * at a time; the PSD arrays are the caller's and are accumulated into, never cleared. The
 * FFTs go through fft.h's plan cache (thread-safe). */
#ifndef ENG_SPECTRUM_H
#define ENG_SPECTRUM_H

#include <stddef.h>

#include "eng.h"

/* The segment length for a resolution of about resolution_hz at fs: ceil(fs / resolution_hz)
 * points, at least 16 and at most ENG_WELCH_MAX_SEGMENT (limits.h), rounded up to a fast FFT
 * size (which may be odd); if that exceeds n, n rounded down to even. fs and resolution_hz
 * positive and finite, n >= 16. */
size_t eng_welch_length(size_t n, double fs, double resolution_hz);

/* The segments of L (2 <= L <= n) points with a hop of L / 2 that fit in n samples. */
size_t eng_welch_segments(size_t n, size_t L);

typedef struct eng_welch eng_welch;

/* A workspace for segments of L points (>= 2) sampled at fs Hz (> 0), each periodogram
 * weighted 1 / nseg (nseg >= 1: the number of segments the caller will add). complex_input: 0
 * for eng_welch_add_real, 1 for eng_welch_add_complex. On ENG_OK *out is new (free with
 * eng_welch_free). Errors: ENG_EINVAL, ENG_ENOMEM (then *out is NULL). */
int eng_welch_alloc(size_t L, double fs, size_t nseg, int complex_input, eng_welch **out);
/* Frees w; w may be NULL. */
void eng_welch_free(eng_welch *w);

/* Adds the weighted one-sided periodogram of the real segment seg[0..L-1] (mean removed) to
 * psd[0..L/2]. w must be a real workspace. ENG_OK, or the FFT's error. */
int eng_welch_add_real(eng_welch *w, const double *seg, double *psd);

/* Adds the weighted periodogram of the complex segment x + i y (x, y: L points; each mean
 * removed) to psd2[0..L-1] (two-sided, FFT order) and, when psd is not NULL, that of x alone to
 * psd[0..L/2] (one-sided; from the same FFT). w must be a complex workspace. ENG_OK, or the
 * FFT's error. */
int eng_welch_add_complex(eng_welch *w, const double *x, const double *y, double *psd, double *psd2);

/* Welch's estimate over a whole signal of n samples: every segment of L points (hop L / 2,
 * eng_welch_segments of them) added with eng_welch_add_complex to psd2[0..L-1] and, when psd is
 * not NULL, psd[0..L/2]; the caller zeroes both. 2 <= L <= n. ENG_OK, ENG_EINVAL,
 * ENG_ENOMEM, or the FFT's error. */
int eng_welch_complex(const double *x, const double *y, size_t n, size_t L, double fs, double *psd,
		      double *psd2);

/* Two-sided spectrum of the complex signal x + i y of n samples uniform at fs Hz, for the orbit
 * of a whirling centre: positive frequencies are forward whirl, negative backward. Segments of
 * eng_welch_length(n, fs, resolution_hz) points. On ENG_OK *frequency_hz (ascending over
 * (-fs/2, fs/2]) and *psd (units^2/Hz) are new arrays of *nout points (caller frees both).
 * Errors: ENG_EINVAL (n < 16, fs or resolution_hz not finite and positive, a non-finite
 * sample), ENG_ENOMEM. */
int eng_welch_orbit(const double *x, const double *y, size_t n, double fs, double resolution_hz,
		    double **frequency_hz, double **psd, size_t *nout);

#endif
