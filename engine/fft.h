/* engine/fft.h: real FFTs through FFTW3 with a plan cache. Plans are created under one
 * lock and reused (FFTW's planner is not thread-safe; execution with new arrays is). */
#ifndef ENG_FFT_H
#define ENG_FFT_H

#include <stddef.h>

#include "eng.h"

/* Forward real-to-complex transform of n samples: out[0..n/2] = sum_k in[k] e^{-2 pi i jk/n}
 * (unnormalised). in and out are the caller's (any alignment). Thread-safe.
 * Errors: ENG_EINVAL (n < 1), ENG_ENOMEM. */
int eng_fft_r2c(size_t n, const double *in, eng_cplx *out);

/* Inverse complex-to-real transform: out[k] = (1/n) sum_j in[j] e^{+2 pi i jk/n}, using
 * in[0..n/2] (Hermitian symmetry implied). Normalised so that c2r(r2c(x)) = x. in is not
 * modified. Thread-safe. */
int eng_fft_c2r(size_t n, const eng_cplx *in, double *out);

/* Complex-to-complex transform of n points, sign -1 (forward) or +1 (inverse,
 * unnormalised). Thread-safe. */
int eng_fft_c2c(size_t n, int sign, const eng_cplx *in, eng_cplx *out);

/* Smallest n' >= n of the form 2^a 3^b 5^c (fast FFT sizes). */
size_t eng_fft_good_size(size_t n);

#endif
