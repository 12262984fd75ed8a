/* engine/survey.c: survey interpolation and the soft-string normal force (survey.h), after
 * Johancsik, Friesen & Dawson, "Torque and drag in directional wells", JPT 36(6), 1984.
 * Inclination and azimuth are linear in measured depth between stations, so the tension
 * integral dT/ds = -w cos(inc) has the closed form (sin i1 - sin i0) / (di/ds) per piece. */
#include "survey.h"

#include <math.h>

#define FLAT_INC 1e-9 /* rad: below this change across a piece, cos(inc) is its midpoint value */

int eng_survey_check(const eng_survey *s, int *bad)
{
	int st = ENG_OK, i = 0;
	if (!s || s->n < 0 || (s->n > 0 && (!s->md || !s->inc))) {
		st = ENG_EINVAL;
		goto out;
	}
	for (i = 0; i < s->n; i++) {
		if (!isfinite(s->md[i]) || (i > 0 && !(s->md[i] > s->md[i - 1])) || !isfinite(s->inc[i]) ||
		    s->inc[i] < 0 || s->inc[i] > M_PI || (s->azi && !isfinite(s->azi[i]))) {
			st = ENG_EINVAL;
			goto out;
		}
	}
out:
	if (bad)
		*bad = st ? i : -1;
	return st;
}

/* index j of the station interval [md[j], md[j+1]) holding md, -1 above the first, n-1 below
 * the last */
static int interval(const eng_survey *s, double md)
{
	int lo = -1, hi = s->n - 1;
	if (md >= s->md[hi])
		return hi;
	while (hi - lo > 1) { /* md[lo] <= md < md[hi], md[-1] = -inf */
		int mid = (lo + hi) / 2;
		if (md >= s->md[mid])
			lo = mid;
		else
			hi = mid;
	}
	return lo;
}

void eng_survey_at(const eng_survey *s, double md, double *inc, double *dinc, double *dazi)
{
	double i0 = 0, di = 0, da = 0;
	if (s && s->n > 0) {
		int j = interval(s, md);
		if (j < 0)
			i0 = s->inc[0];
		else if (j >= s->n - 1)
			i0 = s->inc[s->n - 1];
		else {
			double h = s->md[j + 1] - s->md[j];
			di = (s->inc[j + 1] - s->inc[j]) / h;
			i0 = s->inc[j] + di * (md - s->md[j]);
			if (s->azi)
				da = remainder(s->azi[j + 1] - s->azi[j], 2 * M_PI) / h;
		}
	}
	if (inc)
		*inc = i0;
	if (dinc)
		*dinc = di;
	if (dazi)
		*dazi = da;
}

double eng_survey_buoyed_weight(const eng_model *m, const eng_section *sec)
{
	double ro = sec->outer_diameter / 2, ri = sec->inner_diameter / 2;
	double A = M_PI * (ro * ro - ri * ri);
	double rf = m->mud.present ? m->mud.density : 0;
	return ENG_STANDARD_GRAVITY * A * (sec->material.density - rf);
}

/* the next breakpoint (section junction or station) strictly above x, capped at b */
static double next_break(const eng_model *m, const eng_survey *s, double x, double b)
{
	double nb = b, acc = 0;
	for (int i = 0; i < m->nsections; i++) {
		acc += m->sections[i].length;
		if (acc > x && acc < nb)
			nb = acc;
	}
	for (int j = 0; s && j < s->n; j++)
		if (s->md[j] > x && s->md[j] < nb)
			nb = s->md[j];
	return nb;
}

/* integral of w cos(inc) over [a, b] */
static double wcos_integral(const eng_model *m, const eng_survey *s, double a, double b)
{
	double sum = 0, x = a;
	while (x < b) {
		double y = next_break(m, s, x, b), i0, i1;
		int k = eng_model_section_at(m, 0.5 * (x + y));
		double w = eng_survey_buoyed_weight(m, &m->sections[k < 0 ? m->nsections - 1 : k]);
		eng_survey_at(s, x, &i0, NULL, NULL);
		eng_survey_at(s, y, &i1, NULL, NULL);
		if (fabs(i1 - i0) < FLAT_INC)
			sum += w * cos(0.5 * (i0 + i1)) * (y - x);
		else
			sum += w * (sin(i1) - sin(i0)) / ((i1 - i0) / (y - x));
		x = y;
	}
	return sum;
}

int eng_survey_normal_force(const eng_model *m, const eng_survey *s, eng_normal_model model,
			    double bit_tension, int n, const double *at, double *T, double *N)
{
	int st = ENG_OK;
	double L;
	if (!m || eng_model_check(m) || (s && eng_survey_check(s, NULL)) || n < 0 || (n > 0 && !at) ||
	    !isfinite(bit_tension) || (model != ENG_NORMAL_GRAVITY && model != ENG_NORMAL_SOFT_STRING)) {
		st = ENG_EINVAL;
		goto out;
	}
	L = eng_model_length(m);
	for (int i = 0; i < n; i++)
		if (!(at[i] >= 0 && at[i] <= L * (1 + 1e-12)) || (i > 0 && at[i] < at[i - 1])) {
			st = ENG_EINVAL;
			goto out;
		}
	double t = bit_tension, above = L;
	for (int i = n - 1; i >= 0; i--) {
		double x = fmin(at[i], L);
		t += wcos_integral(m, s, x, above);
		above = x;
		double inc, di, da;
		eng_survey_at(s, x, &inc, &di, &da);
		int k = eng_model_section_at(m, x < L ? x : L);
		/* a junction belongs to the section below it for the weight: the lower one */
		if (x < L && k + 1 < m->nsections) {
			double acc = 0;
			for (int j = 0; j <= k; j++)
				acc += m->sections[j].length;
			if (fabs(acc - x) <= 1e-12 * fmax(1, L))
				k++;
		}
		double w = eng_survey_buoyed_weight(m, &m->sections[k < 0 ? m->nsections - 1 : k]);
		double nn = w * sin(inc);
		if (model == ENG_NORMAL_SOFT_STRING) {
			double b = t * sin(inc) * da, p = w * sin(inc) - t * di;
			nn = sqrt(b * b + p * p);
		}
		if (T)
			T[i] = t;
		if (N)
			N[i] = fabs(nn);
	}
out:
	return st;
}
