/* engine/band.h: real and complex band matrices in LAPACK general band storage with their
 * banded LU (dgbtrf/dgbtrs, zgbtrf/zgbtrs). Used by fem3d.c and hht.c (real), idsm.c (complex).
 *
 * Storage (the layout dgbtrf and zgbtrf take): an n x n matrix with kl sub- and ku
 * super-diagonals in ldab = 2 kl + ku + 1 rows (the first kl rows are LU fill-in space),
 * column-major, entry (i, j) at ab[kl + ku + i - j + j ldab] for j - ku <= i <= j + kl. Plain
 * data: the owner allocates with eng_band_alloc / eng_zband_alloc and frees with the matching
 * _free; a matrix is not shared between threads while it is written or factored. The
 * pivots of the last factorisation live in the matrix (allocated with it), so factoring and
 * solving inside an iteration never allocate. The functions both types have are written once,
 * in band_tmpl.h, which band.c instantiates for double and for eng_cplx. */
#ifndef ENG_BAND_H
#define ENG_BAND_H

#include "eng.h"

/* ==== Real ========================================================================= */

typedef struct {
	int n, kl, ku, ldab;
	double *ab;
	int *piv; /* n row interchanges of the last eng_band_lu (private to band.c) */
} eng_band;

/* Allocates a zero n x n band matrix (n >= 0, kl, ku >= 0). ENG_OK, ENG_EINVAL, ENG_ENOMEM;
 * on error *b is empty (safe to free). */
int eng_band_alloc(eng_band *b, int n, int kl, int ku);
/* Frees the storage and empties *b; b may be NULL or empty. */
void eng_band_free(eng_band *b);
void eng_band_zero(eng_band *b);
/* Entry (i, j); 0 outside the band. */
double eng_band_get(const eng_band *b, int i, int j);
/* Adds v to entry (i, j); ENG_ERANGE (nothing added) when (i, j) lies outside the band. */
int eng_band_add(eng_band *b, int i, int j, double v);
/* y = A x (n values each, y and x distinct). */
void eng_band_mv(const eng_band *a, const double *x, double *y);
/* y += s x for two band matrices of the same n; x's band must lie inside y's (ENG_EINVAL
 * otherwise). */
int eng_band_axpy(eng_band *y, double s, const eng_band *x);
/* Rows and columns i with held[i] != 0 become those of the identity (a degree of freedom
 * held at zero: the right-hand side's entry i must be 0 too). held may be NULL (none). */
void eng_band_hold(eng_band *b, const unsigned char *held);

/* Factors b in place, P A = L U (dgbtrf). No scan for NaN (LAPACKE's costs 13% of a whirl
 * run): a non-finite matrix gives a non-finite solution, which callers check. Errors:
 * ENG_ESING (an exactly zero pivot; b holds the partial factors), ENG_ELAPACK. */
int eng_band_lu(eng_band *b);
/* Solves A x = r in place (r, n values, becomes x) with the factors of eng_band_lu (dgbtrs).
 * ENG_OK or ENG_ELAPACK. */
int eng_band_lu_solve(const eng_band *b, double *r);

/* ==== Complex ====================================================================== */

typedef struct {
	int n, kl, ku, ldab;
	eng_cplx *ab;
	int *piv; /* n row interchanges of the last eng_zband_lu or eng_zband_solve */
} eng_zband;

/* As the real ones. n may be 0 (a system whose every degree of freedom is held): then the
 * factorisation and the solves do nothing and succeed. */
int eng_zband_alloc(eng_zband *b, int n, int kl, int ku);
void eng_zband_free(eng_zband *b);
void eng_zband_zero(eng_zband *b);
eng_cplx eng_zband_get(const eng_zband *b, int i, int j);
int eng_zband_add(eng_zband *b, int i, int j, eng_cplx v);
/* y = A x (n values each, y and x distinct). */
void eng_zband_mv(const eng_zband *a, const eng_cplx *x, eng_cplx *y);

/* Factors b in place (zgbtrf, with LAPACKE's NaN scan: a NaN entry is ENG_ELAPACK).
 * Errors: ENG_ESING (an exactly zero pivot; b holds the partial factors), ENG_ELAPACK. */
int eng_zband_lu(eng_zband *b);
/* Solves A x = r in place with the factors of eng_zband_lu (zgbtrs). ENG_OK or ENG_ELAPACK. */
int eng_zband_lu_solve(const eng_zband *b, eng_cplx *r);
/* Factors and solves in one call (zgbsv: the same arithmetic as eng_zband_lu then
 * eng_zband_lu_solve); b is overwritten by its factors. Errors as eng_zband_lu. */
int eng_zband_solve(eng_zband *b, eng_cplx *r);

#endif
