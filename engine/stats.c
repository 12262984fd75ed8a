/* engine/stats.c: order statistics of double arrays (stats.h): Hoare's selection and a median
 * that brackets the middle of a long array from a sorted sample first (Floyd and Rivest). */
#include "stats.h"

#include <math.h>
#include <stdlib.h>

#include "limits.h" /* ENG_MEDIAN_SAMPLE */

double eng_select_kth(double *v, size_t n, size_t k)
{
	size_t lo = 0, hi = n - 1;
	while (lo < hi) {
		double p = v[lo + (hi - lo) / 2];
		size_t i = lo, j = hi;
		while (i <= j) {
			while (v[i] < p)
				i++;
			while (v[j] > p)
				j--;
			if (i <= j) {
				double t = v[i];
				v[i] = v[j];
				v[j] = t;
				i++;
				if (j == 0)
					break;
				j--;
			}
		}
		if (k <= j)
			hi = j;
		else if (k >= i)
			lo = i;
		else
			break;
	}
	return v[k];
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return (x > y) - (x < y);
}


/* Brackets the order statistics k - 1 and k of v[0..n-1] (n >= 4 ENG_MEDIAN_SAMPLE, 1 <= k < n)
 * between two values of a sorted regular sample of it (Floyd and Rivest's idea), counts the
 * values below and in [lo, hi] in one branch-free pass, and when both statistics fall in
 * the band moves it to v[0..nb) (v is reordered): *below values lie under lo. Returns nb,
 * or 0 when the sample missed (v untouched; the caller selects from the whole). One pass
 * and a selection among a sixteenth of the values, where Hoare's selection over all of them
 * mispredicts a branch at every other comparison. */
static size_t median_band(double *v, size_t n, size_t k, size_t *below)
{
	double smp[ENG_MEDIAN_SAMPLE];
	size_t stride = n / ENG_MEDIAN_SAMPLE;
	for (size_t j = 0; j < ENG_MEDIAN_SAMPLE; j++)
		smp[j] = v[j * stride + stride / 2];
	qsort(smp, ENG_MEDIAN_SAMPLE, sizeof *smp, cmp_double);
	/* The sample rank of k is k / stride, within sqrt(ENG_MEDIAN_SAMPLE) / 2 = 32 of it (one
	 * standard deviation) for values in random order: 128 either side is 4 of them. */
	long ks = (long)(k / stride), d = 128;
	double lo = smp[ks - d < 0 ? 0 : ks - d];
	double hi = smp[ks + d > ENG_MEDIAN_SAMPLE - 1 ? ENG_MEDIAN_SAMPLE - 1 : ks + d];
	size_t nlo = 0, nin = 0;
	for (size_t i = 0; i < n; i++) {
		nlo += v[i] < lo;
		nin += (v[i] >= lo) & (v[i] <= hi);
	}
	if (!(k >= nlo + 1 && k < nlo + nin))
		return 0;
	size_t nb = 0;
	for (size_t i = 0; i < n; i++) {
		double x = v[i];
		v[nb] = x;
		nb += (x >= lo) & (x <= hi);
	}
	*below = nlo;
	return nb;
}

double eng_median(double *v, size_t n)
{
	if (n == 0)
		return NAN;
	const int even = n % 2 == 0;
	size_t k = n / 2, below = 0, nb = n >= 4 * ENG_MEDIAN_SAMPLE ? median_band(v, n, k, &below) : 0;
	if (nb) {
		/* k - 1 and k both in the band: the same order statistics, from the band. */
		n = nb;
		k -= below;
	}
	double m = eng_select_kth(v, n, k);
	if (even) {
		double lo = v[0];
		for (size_t i = 1; i < k; i++)
			if (v[i] > lo)
				lo = v[i];
		m = 0.5 * (m + lo);
	}
	return m;
}
