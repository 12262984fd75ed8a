/* engine/fft.c: FFTW3 plan cache and transforms (see fft.h). Plans are made with
 * FFTW_ESTIMATE | FFTW_UNALIGNED on scratch arrays and executed with the new-array API on
 * private aligned copies, so callers' buffers need no alignment and are never clobbered. */
#include "fft.h"
#include "limits.h"

#include <fftw3.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>


enum { K_R2C, K_C2R, K_C2C_FWD, K_C2C_INV };

typedef struct {
	int kind;
	size_t n;
	fftw_plan plan;
	int users; /* executions in progress (under fft_lock); an entry in use is never evicted */
} fft_entry;

static pthread_mutex_t fft_lock = PTHREAD_MUTEX_INITIALIZER;
static fft_entry fft_cache[ENG_FFT_CACHE_PLANS];
static int fft_next;

/* A plan for (kind, n): from the cache, or made and cached in a slot nobody is using.
 * *slot: its cache index, or -1 for a plan the caller destroys (every slot busy). */
static fftw_plan fft_plan(int kind, size_t n, int *slot)
{
	fftw_plan p = NULL;
	*slot = -1;
	pthread_mutex_lock(&fft_lock);
	for (int i = 0; i < ENG_FFT_CACHE_PLANS; i++)
		if (fft_cache[i].plan && fft_cache[i].kind == kind && fft_cache[i].n == n) {
			fft_cache[i].users++;
			*slot = i;
			p = fft_cache[i].plan;
			goto out;
		}
	double *r = fftw_malloc(sizeof(double) * (n + 2));
	fftw_complex *c = fftw_malloc(sizeof(fftw_complex) * (n + 1));
	fftw_complex *c2 = fftw_malloc(sizeof(fftw_complex) * (n + 1));
	if (r && c && c2) {
		unsigned fl = FFTW_ESTIMATE | FFTW_UNALIGNED;
		int ni = (int)n;
		if (kind == K_R2C)
			p = fftw_plan_dft_r2c_1d(ni, r, c, fl);
		else if (kind == K_C2R)
			p = fftw_plan_dft_c2r_1d(ni, c, r, fl | FFTW_DESTROY_INPUT);
		else
			p = fftw_plan_dft_1d(ni, c, c2, kind == K_C2C_FWD ? FFTW_FORWARD : FFTW_BACKWARD, fl);
	}
	fftw_free(r);
	fftw_free(c);
	fftw_free(c2);
	if (p) {
		/* round-robin over the slots not in use; the plan of an evicted slot is destroyed */
		for (int k = 0; k < ENG_FFT_CACHE_PLANS; k++) {
			int i = (fft_next + k) % ENG_FFT_CACHE_PLANS;
			if (fft_cache[i].users)
				continue;
			if (fft_cache[i].plan)
				fftw_destroy_plan(fft_cache[i].plan);
			fft_cache[i] = (fft_entry){kind, n, p, 1};
			fft_next = (i + 1) % ENG_FFT_CACHE_PLANS;
			*slot = i;
			break;
		}
	}
out:
	pthread_mutex_unlock(&fft_lock);
	return p;
}

/* After an execution: releases the cache slot, or destroys an uncached plan. */
static void fft_release(fftw_plan p, int slot)
{
	pthread_mutex_lock(&fft_lock);
	if (slot >= 0)
		fft_cache[slot].users--;
	else if (p)
		fftw_destroy_plan(p); /* the planner's lock covers destruction too */
	pthread_mutex_unlock(&fft_lock);
}

int eng_fft_r2c(size_t n, const double *in, eng_cplx *out)
{
	if (n < 1 || n > (size_t)1 << 30 || !in || !out)
		return ENG_EINVAL;
	int slot;
	fftw_plan p = fft_plan(K_R2C, n, &slot);
	if (!p)
		return ENG_ENOMEM;
	double *tmp = fftw_malloc(sizeof(double) * n);
	if (tmp) {
		memcpy(tmp, in, sizeof(double) * n);
		fftw_execute_dft_r2c(p, tmp, (fftw_complex *)out);
		fftw_free(tmp);
	}
	fft_release(p, slot);
	return tmp ? ENG_OK : ENG_ENOMEM;
}

int eng_fft_c2r(size_t n, const eng_cplx *in, double *out)
{
	if (n < 1 || n > (size_t)1 << 30 || !in || !out)
		return ENG_EINVAL;
	int slot;
	fftw_plan p = fft_plan(K_C2R, n, &slot);
	if (!p)
		return ENG_ENOMEM;
	size_t nc = n / 2 + 1;
	fftw_complex *tmp = fftw_malloc(sizeof(fftw_complex) * nc);
	if (tmp) {
		memcpy(tmp, in, sizeof(fftw_complex) * nc);
		fftw_execute_dft_c2r(p, tmp, out);
		fftw_free(tmp);
	}
	fft_release(p, slot);
	if (!tmp)
		return ENG_ENOMEM;
	double s = 1.0 / (double)n;
	for (size_t k = 0; k < n; k++)
		out[k] *= s;
	return ENG_OK;
}

int eng_fft_c2c(size_t n, int sign, const eng_cplx *in, eng_cplx *out)
{
	if (n < 1 || n > (size_t)1 << 30 || !in || !out || (sign != -1 && sign != 1))
		return ENG_EINVAL;
	int slot;
	fftw_plan p = fft_plan(sign < 0 ? K_C2C_FWD : K_C2C_INV, n, &slot);
	if (!p)
		return ENG_ENOMEM;
	fftw_complex *tmp = fftw_malloc(sizeof(fftw_complex) * n);
	if (tmp) {
		memcpy(tmp, in, sizeof(fftw_complex) * n);
		fftw_execute_dft(p, tmp, (fftw_complex *)out);
		fftw_free(tmp);
	}
	fft_release(p, slot);
	return tmp ? ENG_OK : ENG_ENOMEM;
}

size_t eng_fft_good_size(size_t n)
{
	if (n < 1)
		return 1;
	for (size_t m = n;; m++) {
		size_t k = m;
		while (k % 2 == 0)
			k /= 2;
		while (k % 3 == 0)
			k /= 3;
		while (k % 5 == 0)
			k /= 5;
		if (k == 1)
			return m;
	}
}
