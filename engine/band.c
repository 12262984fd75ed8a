/* engine/band.c: real and complex band matrices in LAPACK general band storage and their
 * banded LU (band.h); the assembled FE matrices, the HHT iteration matrix, the IDSM system. */
#include "band.h"

#include <lapacke.h>
#include <stdlib.h>
#include <string.h>

/* The pivots are stored as int in the public struct. */
_Static_assert(sizeof(lapack_int) == sizeof(int), "band.h stores LAPACK pivots as int");

/* The offset of entry (i, j) in ab. */
static size_t at(int kl, int ku, int ldab, int i, int j)
{
	return (size_t)(kl + ku + i - j) + (size_t)j * (size_t)ldab;
}

static int inside(int n, int kl, int ku, int i, int j)
{
	return i >= 0 && j >= 0 && i < n && j < n && i - j <= kl && j - i <= ku;
}

/* Sizes and a zeroed block of ldab n elements of size elem, plus n pivots; ENG_OK,
 * ENG_EINVAL, ENG_ENOMEM. n == 0 still allocates one element so that ab is never NULL. */
static int alloc_common(int n, int kl, int ku, size_t elem, void **ab, int **piv, int *ldab)
{
	*ab = NULL;
	*piv = NULL;
	*ldab = 0;
	if (n < 0 || kl < 0 || ku < 0)
		return ENG_EINVAL;
	int ld = 2 * kl + ku + 1;
	size_t cols = n > 0 ? (size_t)n : 1;
	*ab = calloc((size_t)ld * cols, elem);
	*piv = malloc(sizeof(int) * cols);
	if (!*ab || !*piv) {
		free(*ab);
		free(*piv);
		*ab = NULL;
		*piv = NULL;
		return ENG_ENOMEM;
	}
	*ldab = ld;
	return ENG_OK;
}

/* The status of a banded LU (info of ?gbtrf or ?gbsv): info > 0 is an exactly zero pivot. */
static int lu_status(lapack_int info)
{
	return info > 0 ? ENG_ESING : info < 0 ? ENG_ELAPACK : ENG_OK;
}

/* The status of a banded solve (info of ?gbtrs). */
static int solve_status(lapack_int info)
{
	return info ? ENG_ELAPACK : ENG_OK;
}

/* ==== The code both types share (band_tmpl.h, once per type) ======================= */

/* Real: no NaN scan in the factorisation or the solve (band.h: eng_band_lu). */
#define BAND_T	   double
#define BAND_S	   eng_band
#define BAND_FN(f) eng_band_##f
#define BAND_GBTRF LAPACKE_dgbtrf_work
#define BAND_GBTRS LAPACKE_dgbtrs_work
#include "band_tmpl.h"

/* Complex: LAPACKE's NaN scan kept (band.h: eng_zband_lu). */
#define BAND_T	   eng_cplx
#define BAND_S	   eng_zband
#define BAND_FN(f) eng_zband_##f
#define BAND_GBTRF LAPACKE_zgbtrf
#define BAND_GBTRS LAPACKE_zgbtrs
#include "band_tmpl.h"

/* ==== Real only ==================================================================== */

int eng_band_axpy(eng_band *y, double s, const eng_band *x)
{
	if (y->n != x->n || x->kl > y->kl || x->ku > y->ku)
		return ENG_EINVAL;
	int n = x->n;
	for (int j = 0; j < n; j++) {
		int i0 = j - x->ku < 0 ? 0 : j - x->ku, i1 = j + x->kl > n - 1 ? n - 1 : j + x->kl;
		const double *cx = x->ab + (size_t)j * x->ldab + x->kl + x->ku - j;
		double *cy = y->ab + (size_t)j * y->ldab + y->kl + y->ku - j;
		for (int i = i0; i <= i1; i++)
			cy[i] += s * cx[i];
	}
	return ENG_OK;
}

void eng_band_hold(eng_band *b, const unsigned char *held)
{
	if (!held)
		return;
	for (int i = 0; i < b->n; i++) {
		if (!held[i])
			continue;
		/* row i spans columns i - kl .. i + ku, column i rows i - ku .. i + kl */
		for (int j = i - b->kl < 0 ? 0 : i - b->kl; j <= i + b->ku && j < b->n; j++)
			b->ab[at(b->kl, b->ku, b->ldab, i, j)] = 0.0;
		for (int j = i - b->ku < 0 ? 0 : i - b->ku; j <= i + b->kl && j < b->n; j++)
			b->ab[at(b->kl, b->ku, b->ldab, j, i)] = 0.0;
		b->ab[at(b->kl, b->ku, b->ldab, i, i)] = 1.0;
	}
}

/* ==== Complex only ================================================================= */

int eng_zband_solve(eng_zband *b, eng_cplx *r)
{
	if (b->n == 0)
		return ENG_OK;
	lapack_int info =
	    LAPACKE_zgbsv(LAPACK_COL_MAJOR, b->n, b->kl, b->ku, 1, b->ab, b->ldab, b->piv, r, b->n);
	return lu_status(info);
}
