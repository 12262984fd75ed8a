/* engine/critical.c: critical rotation speeds of the BHA (sec. 4.2.7, Fig. 4.9): crossings
 * of the excitation lines f = n rpm/60 with the forward and backward whirl frequencies,
 * found by bisecting the Wittrick-Williams count (critical.h), none missed between samples. */
#include "critical.h"
#include "limits.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define CRIT_MIN_RPM 1e-6 /* rev/min: the count at 0 rpm is at 0 Hz (a pole of free modes) */

typedef struct {
	const eng_model *m;
	const eng_critical_params *p;
	const eng_control *ctl;
	eng_critical_speed *v;
	int n, cap;
} crit_state;

/* J_d(N): whirl frequencies of direction `whirl` below order * N / 60 at spin N (rpm). */
static int count_at(const crit_state *s, double rpm, int order, int whirl, int *count)
{
	eng_chain *ch = NULL;
	double spin = fmax(rpm, CRIT_MIN_RPM) * 2.0 * M_PI / 60.0;
	eng_lateral_opts o = {.param = ENG_BEAM_FREQUENCY,
			      .spin = spin,
			      .whirl = whirl,
			      .wob = s->p->wob,
			      .axial_load = s->p->axial_load};
	int st = eng_control_check(s->ctl);
	if (!st)
		st = eng_lateral_chain_alloc(s->m, &o, NULL, 0, NULL, 0, &ch, NULL);
	if (!st)
		st = eng_chain_count(ch, order * spin, count);
	eng_chain_free(ch);
	return st;
}

static int push(crit_state *s, double rpm, int order, int whirl, int mode)
{
	if (s->n == s->cap) {
		if (s->cap >= ENG_CRITICAL_MAX_SPEEDS)
			return ENG_ERANGE;
		int nc = s->cap ? 2 * s->cap : 16;
		eng_critical_speed *v = realloc(s->v, sizeof *v * (size_t)nc);
		if (!v)
			return ENG_ENOMEM;
		s->v = v;
		s->cap = nc;
	}
	s->v[s->n++] = (eng_critical_speed){rpm, order * rpm / 60.0, order, whirl, mode};
	return ENG_OK;
}

/* Every change of the count between a (count ca) and b (count cb), by bisection: a change by
 * k at an interval narrower than the tolerance is k crossings there (a double root). */
static int bisect(crit_state *s, double a, int ca, double b, int cb, int order, int whirl)
{
	double rtol = s->p->rtol > 0 ? s->p->rtol : 1e-9;
	int st = ENG_OK;
	while (ca != cb) {
		/* narrow [a, b] to the first change of the count */
		double lo = a, hi = b;
		int clo = ca, chi = cb;
		while (hi - lo > rtol * fmax(hi, 1.0)) {
			double mid = 0.5 * (lo + hi);
			int cm = 0;
			if ((st = count_at(s, mid, order, whirl, &cm)))
				return st;
			if (cm != clo) {
				hi = mid;
				chi = cm;
			} else {
				lo = mid;
			}
		}
		double rpm = 0.5 * (lo + hi);
		/* the count rises as a frequency falls under the line (mode clo+1 ... chi) and
		 * drops as one rises above it (mode chi+1 ... clo) */
		int k0 = chi > clo ? clo + 1 : chi + 1, k1 = chi > clo ? chi : clo;
		for (int k = k0; k <= k1; k++)
			if ((st = push(s, rpm, order, whirl, k)))
				return st;
		a = hi;
		ca = chi;
	}
	return st;
}

static int cmp_speed(const void *x, const void *y)
{
	const eng_critical_speed *a = x, *b = y;
	if (a->rpm != b->rpm)
		return (a->rpm > b->rpm) - (a->rpm < b->rpm);
	if (a->order != b->order)
		return a->order - b->order;
	if (a->whirl != b->whirl)
		return b->whirl - a->whirl; /* forward first */
	return a->mode - b->mode;
}

int eng_critical_speeds(const eng_model *m, const eng_critical_params *p, const eng_control *ctl,
			eng_critical_speed **out, int *n, int *buckled)
{
	int st = ENG_OK;
	crit_state s = {m, p, ctl, NULL, 0, 0};
	eng_modal_result *mr = NULL;
	*out = NULL;
	*n = 0;
	*buckled = 0;
	if (!p || !(p->rpm_from >= 0) || !(p->rpm_to > p->rpm_from) || !isfinite(p->rpm_to) ||
	    p->samples < 2 || p->samples > ENG_CRITICAL_MAX_SAMPLES || !isfinite(p->wob) || p->norders < 1 ||
	    !p->orders)
		return ENG_EINVAL;
	for (int i = 0; i < p->norders; i++)
		if (p->orders[i] < 1)
			return ENG_EINVAL;
	/* buckled under this WOB? eng_modal_lateral's own check (a non-positive static
	 * stiffness), on the lowest mode of the planar string */
	eng_lateral_params lp = {.modes = 1, .shape_points = 2, .wob = p->wob, .axial_load = p->axial_load};
	st = eng_modal_lateral(m, &lp, ctl, &mr, NULL);
	if (st == ENG_EUNSUPPORTED) {
		*buckled = 1;
		st = ENG_OK;
		goto out;
	}
	if (st)
		goto out;
	for (int oi = 0; oi < p->norders; oi++)
		for (int d = 0; d < 2; d++) {
			int whirl = d == 0 ? 1 : -1, cprev = 0;
			double rprev = p->rpm_from;
			if ((st = count_at(&s, rprev, p->orders[oi], whirl, &cprev)))
				goto out;
			for (int i = 1; i < p->samples; i++) {
				double r = p->rpm_from + (p->rpm_to - p->rpm_from) * i / (p->samples - 1);
				int c = 0;
				if ((st = count_at(&s, r, p->orders[oi], whirl, &c)) ||
				    (st = bisect(&s, rprev, cprev, r, c, p->orders[oi], whirl)))
					goto out;
				rprev = r;
				cprev = c;
			}
			eng_control_progress(ctl, (double)(2 * oi + d + 1) / (2 * p->norders));
		}
	if (s.n > 1)
		qsort(s.v, (size_t)s.n, sizeof *s.v, cmp_speed);
	*out = s.v;
	*n = s.n;
	s.v = NULL;
out:
	eng_modal_result_free(mr);
	free(s.v);
	return st;
}
