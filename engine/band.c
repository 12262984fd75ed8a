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

/* ==== Real ========================================================================= */

int eng_band_alloc(eng_band *b, int n, int kl, int ku)
{
	memset(b, 0, sizeof(*b));
	void *ab;
	int result = alloc_common(n, kl, ku, sizeof(double), &ab, &b->piv, &b->ldab);
	if (result != ENG_OK)
		return result;
	b->ab = ab;
	b->n = n;
	b->kl = kl;
	b->ku = ku;
	return ENG_OK;
}

void eng_band_free(eng_band *b)
{
	if (!b)
		return;
	free(b->ab);
	free(b->piv);
	memset(b, 0, sizeof(*b));
}

void eng_band_zero(eng_band *b)
{
	memset(b->ab, 0, sizeof(double) * (size_t)b->ldab * (size_t)b->n);
}

double eng_band_get(const eng_band *b, int i, int j)
{
	return inside(b->n, b->kl, b->ku, i, j) ? b->ab[at(b->kl, b->ku, b->ldab, i, j)] : 0.0;
}

int eng_band_add(eng_band *b, int i, int j, double v)
{
	if (!inside(b->n, b->kl, b->ku, i, j))
		return ENG_ERANGE;
	b->ab[at(b->kl, b->ku, b->ldab, i, j)] += v;
	return ENG_OK;
}

void eng_band_mv(const eng_band *a, const double *x, double *y)
{
	int n = a->n;
	for (int i = 0; i < n; i++)
		y[i] = 0.0;
	for (int j = 0; j < n; j++) {
		double xj = x[j];
		if (xj == 0.0)
			continue;
		int i0 = j - a->ku < 0 ? 0 : j - a->ku, i1 = j + a->kl > n - 1 ? n - 1 : j + a->kl;
		const double *col = a->ab + (size_t)j * a->ldab + a->kl + a->ku - j;
		for (int i = i0; i <= i1; i++)
			y[i] += col[i] * xj;
	}
}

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

int eng_band_lu(eng_band *b)
{
	if (b->n == 0)
		return ENG_OK;
	lapack_int info = LAPACKE_dgbtrf_work(LAPACK_COL_MAJOR, b->n, b->n, b->kl, b->ku, b->ab, b->ldab, b->piv);
	return info > 0 ? ENG_ESING : info < 0 ? ENG_ELAPACK : ENG_OK;
}

int eng_band_lu_solve(const eng_band *b, double *r)
{
	if (b->n == 0)
		return ENG_OK;
	lapack_int info =
	    LAPACKE_dgbtrs_work(LAPACK_COL_MAJOR, 'N', b->n, b->kl, b->ku, 1, b->ab, b->ldab, b->piv, r, b->n);
	return info ? ENG_ELAPACK : ENG_OK;
}

/* ==== Complex ====================================================================== */

int eng_zband_alloc(eng_zband *b, int n, int kl, int ku)
{
	memset(b, 0, sizeof(*b));
	void *ab;
	int result = alloc_common(n, kl, ku, sizeof(eng_cplx), &ab, &b->piv, &b->ldab);
	if (result != ENG_OK)
		return result;
	b->ab = ab;
	b->n = n;
	b->kl = kl;
	b->ku = ku;
	return ENG_OK;
}

void eng_zband_free(eng_zband *b)
{
	if (!b)
		return;
	free(b->ab);
	free(b->piv);
	memset(b, 0, sizeof(*b));
}

void eng_zband_zero(eng_zband *b)
{
	memset(b->ab, 0, sizeof(eng_cplx) * (size_t)b->ldab * (size_t)b->n);
}

eng_cplx eng_zband_get(const eng_zband *b, int i, int j)
{
	return inside(b->n, b->kl, b->ku, i, j) ? b->ab[at(b->kl, b->ku, b->ldab, i, j)] : 0.0;
}

int eng_zband_add(eng_zband *b, int i, int j, eng_cplx v)
{
	if (!inside(b->n, b->kl, b->ku, i, j))
		return ENG_ERANGE;
	b->ab[at(b->kl, b->ku, b->ldab, i, j)] += v;
	return ENG_OK;
}

void eng_zband_mv(const eng_zband *a, const eng_cplx *x, eng_cplx *y)
{
	int n = a->n;
	for (int i = 0; i < n; i++)
		y[i] = 0.0;
	for (int j = 0; j < n; j++) {
		eng_cplx xj = x[j];
		if (xj == 0.0)
			continue;
		int i0 = j - a->ku < 0 ? 0 : j - a->ku, i1 = j + a->kl > n - 1 ? n - 1 : j + a->kl;
		const eng_cplx *col = a->ab + (size_t)j * a->ldab + a->kl + a->ku - j;
		for (int i = i0; i <= i1; i++)
			y[i] += col[i] * xj;
	}
}

int eng_zband_lu(eng_zband *b)
{
	if (b->n == 0)
		return ENG_OK;
	lapack_int info = LAPACKE_zgbtrf(LAPACK_COL_MAJOR, b->n, b->n, b->kl, b->ku, b->ab, b->ldab, b->piv);
	return info > 0 ? ENG_ESING : info < 0 ? ENG_ELAPACK : ENG_OK;
}

int eng_zband_lu_solve(const eng_zband *b, eng_cplx *r)
{
	if (b->n == 0)
		return ENG_OK;
	lapack_int info = LAPACKE_zgbtrs(LAPACK_COL_MAJOR, 'N', b->n, b->kl, b->ku, 1, b->ab, b->ldab, b->piv, r, b->n);
	return info ? ENG_ELAPACK : ENG_OK;
}

int eng_zband_solve(eng_zband *b, eng_cplx *r)
{
	if (b->n == 0)
		return ENG_OK;
	lapack_int info = LAPACKE_zgbsv(LAPACK_COL_MAJOR, b->n, b->kl, b->ku, 1, b->ab, b->ldab, b->piv, r, b->n);
	return info > 0 ? ENG_ESING : info < 0 ? ENG_ELAPACK : ENG_OK;
}
