/* tests/engine/test_band.c: the real and complex band matrices of engine/band.c against dense
 * LAPACK solves of the same matrices (storage, products, held rows, LU and solves, n = 0). */
#include "band.h"
#include "check.h"

#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

enum { N = 9, KL = 2, KU = 3 };

/* A deterministic, diagonally dominant entry (i, j) inside the band: high-entropy values so
 * that a misplaced entry changes the solution. */
static double entry(int i, int j)
{
	double v = sin(1.2345 * i + 2.385 * j + 0.3);
	return i == j ? 6.0 + v : v;
}

static void test_real(void)
{
	eng_band a, b;
	double A[N * N] = {0}, x[N], y[N], r[N], d[N];
	int st = eng_band_alloc(&a, N, KL, KU) | eng_band_alloc(&b, N, KL, KU);
	CHECK(st == ENG_OK, "real band alloc %d x %d, kl %d ku %d", N, N, KL, KU);
	for (int j = 0; j < N; j++)
		for (int i = 0; i < N; i++)
			if (i - j <= KL && j - i <= KU) {
				eng_band_add(&a, i, j, entry(i, j));
				A[i + N * j] = entry(i, j);
			}
	CHECK(eng_band_add(&a, KL + 1, 0, 1.0) == ENG_ERANGE && eng_band_get(&a, KL + 1, 0) == 0.0,
	      "an entry below the band is refused and reads 0");
	double worst = 0;
	for (int i = 0; i < N; i++)
		x[i] = cos(0.77 * i + 0.1);
	eng_band_mv(&a, x, y);
	for (int i = 0; i < N; i++) {
		double s = 0;
		for (int j = 0; j < N; j++)
			s += A[i + N * j] * x[j];
		worst = fmax(worst, fabs(y[i] - s));
	}
	CHECK(worst <= 1e-14, "A x against the dense product (%.1e, tol 1e-14: same sums, reordered)", worst);
	/* solve against dense dgesv: both backward stable on a dominant matrix, so they agree to
	 * a few ulps of the solution (tol 1e-13, ~500 eps for n = 9) */
	eng_band_axpy(&b, 1.0, &a);
	memcpy(r, y, sizeof r);
	memcpy(d, y, sizeof d);
	st = eng_band_lu(&b);
	if (st == ENG_OK)
		st = eng_band_lu_solve(&b, r);
	lapack_int piv[N];
	LAPACKE_dgesv(LAPACK_COL_MAJOR, N, 1, A, N, piv, d, N);
	worst = 0;
	for (int i = 0; i < N; i++)
		worst = fmax(worst, fabs(r[i] - d[i]) + fabs(r[i] - x[i]));
	CHECK(st == ENG_OK && worst <= 1e-13, "banded LU solve = dense solve = x (%.1e, tol 1e-13)", worst);
	/* held dofs: rows and columns of the identity, the solution 0 there and the rest that of
	 * the reduced system */
	unsigned char held[N] = {0};
	held[0] = held[4] = 1;
	eng_band_zero(&b);
	eng_band_axpy(&b, 1.0, &a);
	eng_band_hold(&b, held);
	int ok = 1;
	for (int i = 0; i < N; i++)
		for (int j = 0; j < N; j++)
			if ((held[i] || held[j]) && eng_band_get(&b, i, j) != (i == j ? 1.0 : 0.0))
				ok = 0;
	CHECK(ok, "held dofs 0 and 4: their rows and columns are the identity's");
	/* a singular matrix: an exactly zero column (the status mapping both types share) */
	eng_band_zero(&b);
	for (int i = 0; i < N; i++)
		if (i != 5)
			eng_band_add(&b, i, i, 1.0);
	CHECK(eng_band_lu(&b) == ENG_ESING, "real, a zero column: ENG_ESING");
	eng_band_free(&a);
	eng_band_free(&b);
	eng_band e;
	st = eng_band_alloc(&e, 0, 1, 1);
	CHECK(st == ENG_OK && eng_band_lu(&e) == ENG_OK && eng_band_lu_solve(&e, NULL) == ENG_OK,
	      "an empty matrix factors and solves");
	eng_band_free(&e);
	CHECK(eng_band_alloc(&e, 3, -1, 0) == ENG_EINVAL && e.ab == NULL, "negative kl: ENG_EINVAL, empty");
	eng_band_free(&e);
}

static void test_complex(void)
{
	eng_zband a, b;
	eng_cplx A[N * N] = {0}, x[N], y[N], r[N], d[N];
	int st = eng_zband_alloc(&a, N, KL, KU) | eng_zband_alloc(&b, N, KL, KU);
	CHECK(st == ENG_OK, "complex band alloc");
	for (int j = 0; j < N; j++)
		for (int i = 0; i < N; i++)
			if (i - j <= KL && j - i <= KU) {
				eng_cplx v = entry(i, j) + I * entry(j + 1, i);
				eng_zband_add(&a, i, j, v);
				eng_zband_add(&b, i, j, v);
				A[i + N * j] = v;
			}
	CHECK(eng_zband_get(&a, 0, KU + 1) == 0.0 && eng_zband_add(&a, 0, KU + 1, 1.0) == ENG_ERANGE,
	      "an entry above the band is refused and reads 0");
	for (int i = 0; i < N; i++)
		x[i] = cos(0.77 * i + 0.1) + I * sin(1.3 * i);
	eng_zband_mv(&a, x, y);
	memcpy(r, y, sizeof r);
	memcpy(d, y, sizeof d);
	/* one-shot zgbsv against dense zgesv (tolerance as for the real case) */
	st = eng_zband_solve(&a, r);
	lapack_int piv[N];
	LAPACKE_zgesv(LAPACK_COL_MAJOR, N, 1, A, N, piv, d, N);
	double worst = 0;
	for (int i = 0; i < N; i++)
		worst = fmax(worst, cabs(r[i] - d[i]) + cabs(r[i] - x[i]));
	CHECK(st == ENG_OK && worst <= 1e-13, "zgbsv solve = dense solve = x (%.1e, tol 1e-13)", worst);
	/* factor once, solve twice: the same arithmetic as the one-shot solve, bit for bit */
	eng_cplx r2[N];
	memcpy(r2, y, sizeof r2);
	st = eng_zband_lu(&b);
	if (st == ENG_OK)
		st = eng_zband_lu_solve(&b, r2);
	CHECK(st == ENG_OK && memcmp(r, r2, sizeof r) == 0, "zgbtrf + zgbtrs = zgbsv, bitwise");
	/* a singular matrix: an exactly zero column */
	eng_zband_zero(&b);
	for (int i = 0; i < N; i++)
		if (i != 3)
			eng_zband_add(&b, i, i, 1.0);
	CHECK(eng_zband_lu(&b) == ENG_ESING, "a zero column: ENG_ESING");
	/* the complex LU keeps LAPACKE's NaN scan (band.h): a NaN entry is refused, not factored */
	eng_zband_add(&b, 3, 3, NAN);
	CHECK(eng_zband_lu(&b) == ENG_ELAPACK, "complex, a NaN entry: ENG_ELAPACK");
	eng_zband_free(&a);
	eng_zband_free(&b);
	eng_zband e;
	st = eng_zband_alloc(&e, 0, 3, 3);
	CHECK(st == ENG_OK && eng_zband_solve(&e, NULL) == ENG_OK,
	      "every dof held (n = 0): solves to nothing");
	eng_zband_free(&e);
}

int main(void)
{
	test_real();
	test_complex();
	return check_done();
}
