/* engine/filter.h: zero-phase Butterworth low-pass filtering (forward-backward second-order
 * sections), used to clean downhole accelerometer logs before whirl identification (sec. 7.3.5). */
#ifndef ENG_FILTER_H
#define ENG_FILTER_H

#include <stddef.h>

#include "eng.h"
#include "limits.h" /* ENG_BUTTER_MAX_ORDER */

/* A digital Butterworth low-pass as cascaded second-order sections (plain data).
 * Section k: H_k(z) = (b[k][0] + b[k][1] z^-1 + b[k][2] z^-2) / (1 + a[k][0] z^-1 + a[k][1] z^-2),
 * each with unit gain at DC, so the cascade passes constants unchanged. */
typedef struct {
	int order;     /* 1 .. ENG_BUTTER_MAX_ORDER */
	int nsections; /* (order + 1) / 2 */
	double b[(ENG_BUTTER_MAX_ORDER + 1) / 2][3];
	double a[(ENG_BUTTER_MAX_ORDER + 1) / 2][2];
	double cutoff_hz, sample_hz;
} eng_butter;

/* Designs an order-`order` Butterworth low-pass with -3 dB at cutoff_hz for a signal sampled
 * at sample_hz: analog prototype poles, bilinear transform with the cutoff pre-warped.
 * Errors: ENG_EINVAL when order is outside 1..ENG_BUTTER_MAX_ORDER, or unless
 * 0 < cutoff_hz < sample_hz / 2 with both finite. Thread-safe, no allocation. */
int eng_butter_design(int order, double cutoff_hz, double sample_hz, eng_butter *f);

/* Samples of padding (odd reflection) the zero-phase filter puts at each end of a signal so
 * that its start-up transient has died out: about three time constants of the slowest pole,
 * ceil(3 sample_hz / cutoff_hz). A signal must have more than 2 * padding samples. */
size_t eng_butter_padding(const eng_butter *f);

/* Zero-phase filtering (forward then backward pass, like filtfilt): y = filtered x, n samples.
 * The magnitude response is |H|^2 (-6 dB at the cutoff) and the phase is zero. Each end is
 * extended by odd reflection over eng_butter_padding() samples and the sections start in the
 * steady state of the first padded value, so constants and slopes pass without transients.
 * x and y may be the same array. work: caller's workspace of n + 2 * padding doubles.
 * Errors: ENG_EINVAL (NULL arrays, n <= 2 * padding: the log is too short for this cutoff).
 * Thread-safe, no allocation. */
int eng_butter_filtfilt(const eng_butter *f, size_t n, const double *x, double *y, double *work);

/* |H(e^{i 2 pi freq_hz / sample_hz})| of one (forward) pass; the zero-phase filter has its square. */
double eng_butter_gain(const eng_butter *f, double freq_hz);

#endif
