/* engine/stats.h: order statistics of double arrays (selection, median), used by the whirl
 * identification (whirlid.c). Pure functions on caller's arrays: they reorder, never allocate. */
#ifndef ENG_STATS_H
#define ENG_STATS_H

#include <stddef.h>

/* The k-th smallest (0-based, k < n, n >= 1) of v[0..n-1], v reordered so that v[k] holds it
 * and no value before k is larger, none after it smaller (Hoare's selection, expected O(n)).
 * NaN-free input. */
double eng_select_kth(double *v, size_t n, size_t k);
/* The median of v[0..n-1] (v reordered): the middle value for odd n, the mean of the two middle
 * ones for even n; NaN for n == 0. NaN-free input. Arrays of 4 ENG_MEDIAN_SAMPLE values or more
 * are first narrowed to a band around the middle found from a regular sample (limits.h). */
double eng_median(double *v, size_t n);

#endif
