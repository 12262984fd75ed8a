/* engine/lat_campbell.c: Campbell diagrams of the BHA (sec. 4.2.7 a-b, Fig. 4.9-4.10):
 * lateral frequencies over a sweep of rpm or WOB, each curve one mode, tracked by mode-shape
 * correlation (MAC) and frequency continuity. */
#include "lateral.h"
#include "limits.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define CAMP_MIN_MAC	0.3   /* below this correlation a point starts a new curve */

void eng_campbell_free(eng_campbell *c)
{
	if (!c)
		return;
	for (int i = 0; i < c->ncurves; i++)
		free(c->curves[i].frequency_hz);
	free(c->curves);
	free(c->sweep);
	free(c);
}

/* MAC of two real shapes (eq. of Allemang): (a.b)^2 / (a.a b.b). */
static double mac(const double *a, const double *b, int n)
{
	double ab = 0, aa = 0, bb = 0;
	for (int i = 0; i < n; i++) {
		ab += a[i] * b[i];
		aa += a[i] * a[i];
		bb += b[i] * b[i];
	}
	return aa > 0 && bb > 0 ? ab * ab / (aa * bb) : 0;
}

typedef struct {
	int whirl;
	double last_hz;
	double *last_shape; /* npts */
} track;

int eng_campbell_lateral(const eng_model *m, const eng_lateral_params *p, eng_sweep what,
			 const double *values, int nvalues, const eng_control *ctl, eng_campbell **out)
{
	int st = ENG_OK;
	eng_campbell *c = NULL;
	track *tr = NULL;
	int ntr = 0, cap = 0, npts = 0;
	eng_modal_result *r = NULL;
	int *wh = NULL;
	*out = NULL;
	if (!p || !values || nvalues < 1 || nvalues > ENG_CAMPBELL_MAX_POINTS || p->modes < 1 ||
	    p->shape_points < 2 || (what != ENG_SWEEP_RPM && what != ENG_SWEEP_WOB))
		return ENG_EINVAL;
	for (int i = 0; i < nvalues; i++)
		if (!isfinite(values[i]))
			return ENG_EINVAL;
	npts = p->shape_points;
	c = calloc(1, sizeof *c);
	if (!c || !(c->sweep = malloc(sizeof(double) * (size_t)nvalues))) {
		st = ENG_ENOMEM;
		goto out;
	}
	c->npoints = nvalues;
	memcpy(c->sweep, values, sizeof(double) * (size_t)nvalues);
	for (int s = 0; s < nvalues; s++) {
		if ((st = eng_control_check(ctl)))
			goto out;
		eng_lateral_params q = *p;
		if (what == ENG_SWEEP_RPM) {
			q.rpm = values[s];
			q.both_whirls = 1; /* curves keep their whirl direction through 0 rpm */
		} else {
			q.wob = values[s];
		}
		/* the inner analysis honours the cancel flag and deadline, not the progress */
		eng_control sub = {0};
		if (ctl) {
			sub = *ctl;
			sub.progress = NULL;
		}
		if ((st = eng_modal_lateral(m, &q, ctl ? &sub : NULL, &r, &wh)))
			goto out;
		/* greedy assignment on MAC - |ln f ratio|, same whirl direction only */
		int n = r->nmodes;
		int *taken_c = calloc((size_t)(ntr ? ntr : 1), sizeof(int));
		int *mode_c = malloc(sizeof(int) * (size_t)(n ? n : 1));
		if (!taken_c || !mode_c) {
			free(taken_c);
			free(mode_c);
			st = ENG_ENOMEM;
			goto out;
		}
		for (int k = 0; k < n; k++)
			mode_c[k] = -1;
		for (;;) {
			double best = -INFINITY;
			int bk = -1, bt = -1;
			for (int k = 0; k < n; k++) {
				if (mode_c[k] >= 0)
					continue;
				for (int t = 0; t < ntr; t++) {
					if (taken_c[t] || tr[t].whirl != wh[k] || !isfinite(tr[t].last_hz))
						continue;
					double mc = mac(tr[t].last_shape, r->modes[k].value, npts);
					if (mc < CAMP_MIN_MAC)
						continue;
					double sc = mc - fabs(log(r->modes[k].frequency_hz / tr[t].last_hz));
					if (sc > best) {
						best = sc;
						bk = k;
						bt = t;
					}
				}
			}
			if (bk < 0)
				break;
			mode_c[bk] = bt;
			taken_c[bt] = 1;
		}
		/* unmatched modes start new curves */
		for (int k = 0; k < n; k++) {
			if (mode_c[k] >= 0)
				continue;
			if (ntr == cap) {
				int nc = cap ? 2 * cap : 16;
				track *t2 = realloc(tr, sizeof *tr * (size_t)nc);
				eng_campbell_curve *c2 = realloc(c->curves, sizeof *c->curves * (size_t)nc);
				if (t2)
					tr = t2;
				if (c2)
					c->curves = c2;
				if (!t2 || !c2) {
					free(taken_c);
					free(mode_c);
					st = ENG_ENOMEM;
					goto out;
				}
				cap = nc;
			}
			tr[ntr] = (track){wh[k], NAN, malloc(sizeof(double) * (size_t)npts)};
			c->curves[ntr] =
			    (eng_campbell_curve){ntr + 1, wh[k], malloc(sizeof(double) * (size_t)nvalues)};
			c->ncurves = ntr + 1;
			if (!tr[ntr].last_shape || !c->curves[ntr].frequency_hz) {
				free(tr[ntr].last_shape);
				ntr++;
				tr[ntr - 1].last_shape = NULL;
				free(taken_c);
				free(mode_c);
				st = ENG_ENOMEM;
				goto out;
			}
			for (int i = 0; i < nvalues; i++)
				c->curves[ntr].frequency_hz[i] = NAN;
			mode_c[k] = ntr++;
		}
		for (int t = 0; t < ntr; t++)
			c->curves[t].frequency_hz[s] = NAN;
		for (int k = 0; k < n; k++) {
			int t = mode_c[k];
			c->curves[t].frequency_hz[s] = r->modes[k].frequency_hz;
			tr[t].last_hz = r->modes[k].frequency_hz;
			memcpy(tr[t].last_shape, r->modes[k].value, sizeof(double) * (size_t)npts);
		}
		free(taken_c);
		free(mode_c);
		eng_modal_result_free(r);
		r = NULL;
		free(wh);
		wh = NULL;
		eng_control_progress(ctl, (double)(s + 1) / nvalues);
	}
	*out = c;
	c = NULL;
out:
	for (int t = 0; t < ntr; t++)
		free(tr[t].last_shape);
	free(tr);
	eng_campbell_free(c);
	eng_modal_result_free(r);
	free(wh);
	return st;
}
