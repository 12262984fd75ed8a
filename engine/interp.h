/* engine/interp.h: monotone piecewise-cubic Hermite interpolation of a table (PCHIP), pointwise
 * and in a power-form table for many evaluations. Pure functions on caller's arrays. */
#ifndef ENG_INTERP_H
#define ENG_INTERP_H

#include <stddef.h>

#include "eng.h"

/* Monotone piecewise-cubic Hermite interpolation (Fritsch-Carlson, with the weighted
 * harmonic-mean slopes of Fritsch-Butland that PCHIP uses) of the table (x[i], y[i]), x strictly
 * increasing, n >= 2; y monotone gives a monotone interpolant; a straight line is reproduced
 * exactly (up to round-off). d: caller's n slopes, filled by eng_pchip_slopes. Outside
 * [x0, x_{n-1}] the end value is returned and *clamped incremented (clamped may be NULL). */
void eng_pchip_slopes(int n, const double *x, const double *y, double *d);
double eng_pchip_eval(int n, const double *x, const double *y, const double *d, double xq, size_t *clamped);

/* The same interpolant in power form per interval, for the millions of evaluations of a
 * log: p(u) = c0 + c1 u + c2 u^2 + c3 u^3 with u = (x - x_i) / h_i, and a search that walks
 * from the previous interval (a sensor's output moves by about one interval per sample).
 * x is borrowed (it must outlive the table). */
typedef struct {
	int n;
	const double *x;
	double y0, yn; /* the end values (clamping) */
	double *c;     /* 5 per interval: 1/h, c0, c1, c2, c3 */
} eng_pchip_table;

/* Builds t from (x, y) and the slopes d of eng_pchip_slopes (n >= 2). ENG_OK or ENG_ENOMEM. */
int eng_pchip_table_init(eng_pchip_table *t, int n, const double *x, const double *y, const double *d);
/* The interpolant at xq, as eng_pchip_eval (clamping and *clamped alike); *at is the interval
 * of the previous call (any value at the first: the search starts mid-table) and is updated. */
double eng_pchip_table_eval(const eng_pchip_table *t, double xq, size_t *clamped, int *at);
/* Frees the coefficients; t may be NULL or zeroed. */
void eng_pchip_table_free(eng_pchip_table *t);

#endif
