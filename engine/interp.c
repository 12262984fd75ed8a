/* engine/interp.c: monotone piecewise-cubic Hermite interpolation (interp.h; Fritsch and
 * Carlson 1980, with Fritsch and Butland's weighted harmonic-mean slopes, as PCHIP). */
#include "interp.h"

#include <math.h>
#include <stdlib.h>

void eng_pchip_slopes(int n, const double *x, const double *y, double *d)
{
	if (n == 2) {
		d[0] = d[1] = (y[1] - y[0]) / (x[1] - x[0]);
		return;
	}
	for (int i = 1; i < n - 1; i++) {
		double h0 = x[i] - x[i - 1], h1 = x[i + 1] - x[i];
		double s0 = (y[i] - y[i - 1]) / h0, s1 = (y[i + 1] - y[i]) / h1;
		if (s0 * s1 <= 0) {
			d[i] = 0;
		} else { /* weighted harmonic mean (Fritsch-Butland): never overshoots */
			double w1 = 2 * h1 + h0, w2 = h1 + 2 * h0;
			d[i] = (w1 + w2) / (w1 / s0 + w2 / s1);
		}
	}
	/* Ends: the three-point formula, limited to keep monotonicity. */
	for (int e = 0; e < 2; e++) {
		int i0 = e ? n - 1 : 0, i1 = e ? n - 2 : 1, i2 = e ? n - 3 : 2;
		double h0 = fabs(x[i1] - x[i0]), h1 = fabs(x[i2] - x[i1]);
		double s0 = (y[i1] - y[i0]) / (x[i1] - x[i0]), s1 = (y[i2] - y[i1]) / (x[i2] - x[i1]);
		double de = ((2 * h0 + h1) * s0 - h0 * s1) / (h0 + h1);
		if (de * s0 <= 0)
			de = 0;
		else if (s0 * s1 <= 0 && fabs(de) > 3 * fabs(s0))
			de = 3 * s0;
		d[i0] = de;
	}
}

double eng_pchip_eval(int n, const double *x, const double *y, const double *d, double xq, size_t *clamped)
{
	if (!(xq > x[0] && xq < x[n - 1])) {
		if (clamped && (xq < x[0] || xq > x[n - 1]))
			(*clamped)++;
		return xq <= x[0] ? y[0] : y[n - 1];
	}
	int lo = 0, hi = n - 1;
	while (hi - lo > 1) {
		int mid = (lo + hi) / 2;
		if (x[mid] <= xq)
			lo = mid;
		else
			hi = mid;
	}
	double h = x[hi] - x[lo], u = (xq - x[lo]) / h;
	double h00 = (1 + 2 * u) * (1 - u) * (1 - u), h10 = u * (1 - u) * (1 - u);
	double h01 = u * u * (3 - 2 * u), h11 = u * u * (u - 1);
	return h00 * y[lo] + h10 * h * d[lo] + h01 * y[hi] + h11 * h * d[hi];
}

int eng_pchip_table_init(eng_pchip_table *t, int n, const double *x, const double *y, const double *d)
{
	t->n = n;
	t->x = x;
	t->y0 = y[0];
	t->yn = y[n - 1];
	t->c = malloc((size_t)(n - 1) * 5 * sizeof(double));
	if (!t->c)
		return ENG_ENOMEM;
	for (int i = 0; i < n - 1; i++) {
		double h = x[i + 1] - x[i], *c = t->c + 5 * i;
		c[0] = 1.0 / h;
		c[1] = y[i];
		c[2] = h * d[i];
		c[3] = 3 * (y[i + 1] - y[i]) - h * (2 * d[i] + d[i + 1]);
		c[4] = 2 * (y[i] - y[i + 1]) + h * (d[i] + d[i + 1]);
	}
	return ENG_OK;
}

double eng_pchip_table_eval(const eng_pchip_table *t, double xq, size_t *clamped, int *at)
{
	const double *x = t->x;
	int n = t->n;
	if (!(xq > x[0] && xq < x[n - 1])) {
		if (clamped && (xq < x[0] || xq > x[n - 1]))
			(*clamped)++;
		return xq <= x[0] ? t->y0 : t->yn;
	}
	int i = *at;
	if (i < 0 || i > n - 2)
		i = (n - 1) / 2;
	while (xq < x[i])
		i--;
	while (xq >= x[i + 1])
		i++;
	*at = i;
	const double *c = t->c + 5 * i;
	double u = (xq - x[i]) * c[0];
	return c[1] + u * (c[2] + u * (c[3] + u * c[4]));
}

void eng_pchip_table_free(eng_pchip_table *t)
{
	if (!t)
		return;
	free(t->c);
	t->c = NULL;
}
