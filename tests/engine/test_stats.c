/* tests/engine/test_stats.c: engine/stats.c (selection, median) and engine/interp.c (PCHIP)
 * against closed forms: order statistics of shuffled 0..n-1 are their ranks, exactly. */
#include "check.h"
#include "interp.h"
#include "limits.h"
#include "stats.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>

/* 0..n-1 in a seeded pseudo-random order (Fisher-Yates with a 64-bit LCG). */
static void shuffled(double *v, size_t n, uint64_t seed)
{
	for (size_t i = 0; i < n; i++)
		v[i] = (double)i;
	for (size_t i = n - 1; i > 0; i--) {
		seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
		size_t j = (size_t)(seed >> 33) % (i + 1);
		double t = v[i];
		v[i] = v[j];
		v[j] = t;
	}
}

static void test_select(void)
{
	enum { N = 1001 };
	static double v[N];
	int bad = 0, order = 0;
	for (size_t k = 0; k < N; k += 37) {
		shuffled(v, N, 7 + k);
		bad += eng_select_kth(v, N, k) != (double)k;
		for (size_t i = 0; i < N; i++) /* the partition the contract promises */
			order += (i < k && v[i] > v[k]) || (i > k && v[i] < v[k]);
	}
	CHECK(bad == 0 && order == 0, "select_kth of shuffled 0..1000 is k, partitioned (%d wrong, %d misplaced)",
	      bad, order);
	double one = 4.5;
	CHECK(eng_select_kth(&one, 1, 0) == 4.5, "select_kth of one value is it");
}

/* Exact: the median of 0..n-1 is (n - 1) / 2 for odd and even n (a half-integer for even). */
static void test_median(void)
{
	size_t sizes[] = {1, 2, 3, 10, 4 * ENG_MEDIAN_SAMPLE - 1, 4 * ENG_MEDIAN_SAMPLE, 100000, 100001};
	int bad = 0;
	for (size_t s = 0; s < sizeof sizes / sizeof *sizes; s++) {
		size_t n = sizes[s];
		double *v = malloc(n * sizeof *v);
		if (!v)
			return;
		shuffled(v, n, 11 + s);
		double m = eng_median(v, n), want = 0.5 * (double)(n - 1);
		if (m != want) {
			bad++;
			printf("# median of %zu: %.17g, want %.17g\n", n, m, want);
		}
		for (size_t i = 0; i < n; i++) /* sorted: the sample path's regular sample */
			v[i] = (double)i;
		bad += eng_median(v, n) != want;
		for (size_t i = 0; i < n; i++) /* ties: a constant array */
			v[i] = 2.25;
		bad += eng_median(v, n) != 2.25;
		free(v);
	}
	CHECK(bad == 0, "median of 0..n-1 is (n-1)/2 exactly, shuffled, sorted and constant, n to 100001 (%d wrong)",
	      bad);
	CHECK(isnan(eng_median(NULL, 0)), "median of nothing is NaN");
}

/* PCHIP reproduces a line exactly (up to round-off) and the power-form table agrees with the
 * pointwise form (both are the same cubic per interval: round-off only, 1e-13 of the range). */
static void test_pchip(void)
{
	double x[7] = {0, 0.3, 1.1, 1.5, 2.8, 3.0, 4.2}, y[7], yc[7] = {0, 0.2, 0.25, 1.4, 1.9, 3.5, 3.6}, d[7];
	for (int i = 0; i < 7; i++)
		y[i] = 2.0 - 0.75 * x[i];
	eng_pchip_slopes(7, x, y, d);
	double worst = 0;
	for (double q = -0.5; q <= 4.7; q += 0.01)
		worst = fmax(worst, fabs(eng_pchip_eval(7, x, y, d, q, NULL) - (2.0 - 0.75 * fmin(fmax(q, 0), 4.2))));
	CHECK(worst < 1e-13, "pchip reproduces a line, clamped outside (err %.2e)", worst);
	eng_pchip_slopes(7, x, yc, d);
	eng_pchip_table t = {0};
	CHECK(eng_pchip_table_init(&t, 7, x, yc, d) == ENG_OK, "pchip table built");
	double diff = 0, prev = -INFINITY;
	int at = -1, mono = 1;
	size_t c1 = 0, c2 = 0;
	for (double q = -0.5; q <= 4.7; q += 0.001) {
		double a = eng_pchip_eval(7, x, yc, d, q, &c1), b = eng_pchip_table_eval(&t, q, &c2, &at);
		diff = fmax(diff, fabs(a - b));
		mono &= a >= prev - 1e-15;
		prev = a;
	}
	eng_pchip_table_free(&t);
	CHECK(diff < 1e-13 * 3.6 && c1 == c2 && c1 > 0, "pchip table = pointwise (%.2e), same clamps (%zu)", diff, c1);
	CHECK(mono, "pchip of monotone data is monotone");
}

int main(void)
{
	test_select();
	test_median();
	test_pchip();
	return check_done();
}
