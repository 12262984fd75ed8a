/* engine/band_tmpl.h: the band-matrix code of band.h written once for any element type; band.c
 * includes it once for the real (eng_band) and once for the complex (eng_zband) matrices.
 *
 * Not a public header (nothing else includes it). Before each inclusion band.c defines
 *   BAND_T          the element type (double, eng_cplx)
 *   BAND_S          the matrix struct (eng_band, eng_zband)
 *   BAND_FN(name)   the public name of a function (eng_band_##name, eng_zband_##name)
 *   BAND_GBTRF      LAPACKE's banded LU of that type, called (layout, m, n, kl, ku, ab, ldab, piv)
 *   BAND_GBTRS      its solve, called (layout, trans, n, kl, ku, nrhs, ab, ldab, piv, b, ldb)
 * and has at(), inside(), alloc_common(), lu_status() and solve_status() in scope; every macro
 * is undefined at the end. The contracts are those of band.h. */

int BAND_FN(alloc)(BAND_S *b, int n, int kl, int ku)
{
	memset(b, 0, sizeof(*b));
	void *ab;
	int result = alloc_common(n, kl, ku, sizeof(BAND_T), &ab, &b->piv, &b->ldab);
	if (result == ENG_OK) {
		b->ab = ab;
		b->n = n;
		b->kl = kl;
		b->ku = ku;
	}
	return result;
}

void BAND_FN(free)(BAND_S *b)
{
	if (!b)
		return;
	free(b->ab);
	free(b->piv);
	memset(b, 0, sizeof(*b));
}

void BAND_FN(zero)(BAND_S *b)
{
	memset(b->ab, 0, sizeof(BAND_T) * (size_t)b->ldab * (size_t)b->n);
}

BAND_T BAND_FN(get)(const BAND_S *b, int i, int j)
{
	return inside(b->n, b->kl, b->ku, i, j) ? b->ab[at(b->kl, b->ku, b->ldab, i, j)] : 0.0;
}

int BAND_FN(add)(BAND_S *b, int i, int j, BAND_T v)
{
	if (!inside(b->n, b->kl, b->ku, i, j))
		return ENG_ERANGE;
	b->ab[at(b->kl, b->ku, b->ldab, i, j)] += v;
	return ENG_OK;
}

void BAND_FN(mv)(const BAND_S *a, const BAND_T *x, BAND_T *y)
{
	int n = a->n;
	for (int i = 0; i < n; i++)
		y[i] = 0.0;
	for (int j = 0; j < n; j++) {
		BAND_T xj = x[j];
		if (xj == 0.0)
			continue;
		int i0 = j - a->ku < 0 ? 0 : j - a->ku, i1 = j + a->kl > n - 1 ? n - 1 : j + a->kl;
		const BAND_T *col = a->ab + (size_t)j * a->ldab + a->kl + a->ku - j;
		for (int i = i0; i <= i1; i++)
			y[i] += col[i] * xj;
	}
}

int BAND_FN(lu)(BAND_S *b)
{
	if (b->n == 0)
		return ENG_OK;
	return lu_status(BAND_GBTRF(LAPACK_COL_MAJOR, b->n, b->n, b->kl, b->ku, b->ab, b->ldab, b->piv));
}

int BAND_FN(lu_solve)(const BAND_S *b, BAND_T *r)
{
	if (b->n == 0)
		return ENG_OK;
	return solve_status(
	    BAND_GBTRS(LAPACK_COL_MAJOR, 'N', b->n, b->kl, b->ku, 1, b->ab, b->ldab, b->piv, r, b->n));
}

#undef BAND_T
#undef BAND_S
#undef BAND_FN
#undef BAND_GBTRF
#undef BAND_GBTRS
