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

/* The sweep's state: the curves so far and the track (last frequency and shape) of each. */
typedef struct {
	eng_campbell *c;
	track *tr;
	int ntr, cap; /* tracks (= curves) and room for them */
	int npts;     /* shape points */
	int nvalues;  /* sweep points */
} sweep_state;

/* Greedy assignment of the modes of one sweep point to the tracks on MAC - |ln f ratio|, same
 * whirl direction only: mode_c[k] gets the track of mode k or -1; taken_c marks the tracks. */
static void match_modes(const sweep_state *ss, const eng_modal_result *r, const int *wh, int *mode_c,
			int *taken_c)
{
	int n = r->nmodes;
	for (int k = 0; k < n; k++)
		mode_c[k] = -1;
	for (;;) {
		double best = -INFINITY;
		int bk = -1, bt = -1;
		for (int k = 0; k < n; k++) {
			if (mode_c[k] >= 0)
				continue;
			for (int t = 0; t < ss->ntr; t++) {
				const track *tk = &ss->tr[t];
				if (taken_c[t] || tk->whirl != wh[k] || !isfinite(tk->last_hz))
					continue;
				double mc = mac(tk->last_shape, r->modes[k].value, ss->npts);
				if (mc < CAMP_MIN_MAC)
					continue;
				double sc = mc - fabs(log(r->modes[k].frequency_hz / tk->last_hz));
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
}

/* A new curve (and track) of the given whirl, NaN at every sweep point: *index gets it.
 * ENG_OK or ENG_ENOMEM (a curve allocated halfway is counted, so the frees find it). */
static int new_curve(sweep_state *ss, int whirl, int *index)
{
	eng_campbell *c = ss->c;
	if (ss->ntr == ss->cap) {
		int nc = ss->cap ? 2 * ss->cap : 16;
		track *t2 = realloc(ss->tr, sizeof *ss->tr * (size_t)nc);
		eng_campbell_curve *c2 = realloc(c->curves, sizeof *c->curves * (size_t)nc);
		if (t2)
			ss->tr = t2;
		if (c2)
			c->curves = c2;
		if (!t2 || !c2)
			return ENG_ENOMEM;
		ss->cap = nc;
	}
	int t = ss->ntr++;
	ss->tr[t] = (track){whirl, NAN, malloc(sizeof(double) * (size_t)ss->npts)};
	c->curves[t] = (eng_campbell_curve){t + 1, whirl, malloc(sizeof(double) * (size_t)ss->nvalues)};
	c->ncurves = t + 1;
	if (!ss->tr[t].last_shape || !c->curves[t].frequency_hz)
		return ENG_ENOMEM;
	for (int i = 0; i < ss->nvalues; i++)
		c->curves[t].frequency_hz[i] = NAN;
	*index = t;
	return ENG_OK;
}

/* Books the modes r (whirl directions wh) of sweep point s on the curves. ENG_OK, ENG_ENOMEM. */
static int add_point(sweep_state *ss, int s, const eng_modal_result *r, const int *wh)
{
	int st = ENG_OK, n = r->nmodes;
	int *taken_c = calloc((size_t)(ss->ntr ? ss->ntr : 1), sizeof(int));
	int *mode_c = malloc(sizeof(int) * (size_t)(n ? n : 1));
	if (!taken_c || !mode_c) {
		st = ENG_ENOMEM;
		goto out;
	}
	match_modes(ss, r, wh, mode_c, taken_c);
	/* unmatched modes start new curves */
	for (int k = 0; k < n; k++)
		if (mode_c[k] < 0 && (st = new_curve(ss, wh[k], &mode_c[k])))
			goto out;
	for (int t = 0; t < ss->ntr; t++)
		ss->c->curves[t].frequency_hz[s] = NAN;
	for (int k = 0; k < n; k++) {
		int t = mode_c[k];
		ss->c->curves[t].frequency_hz[s] = r->modes[k].frequency_hz;
		ss->tr[t].last_hz = r->modes[k].frequency_hz;
		memcpy(ss->tr[t].last_shape, r->modes[k].value, sizeof(double) * (size_t)ss->npts);
	}
out:
	free(taken_c);
	free(mode_c);
	return st;
}

int eng_campbell_lateral(const eng_model *m, const eng_lateral_params *p, eng_sweep what,
			 const double *values, int nvalues, const eng_control *ctl, eng_campbell **out)
{
	int st = ENG_OK;
	sweep_state ss = {0};
	eng_modal_result *r = NULL;
	int *wh = NULL;
	*out = NULL;
	if (!p || !values || nvalues < 1 || nvalues > ENG_CAMPBELL_MAX_POINTS || p->modes < 1 ||
	    p->shape_points < 2 || (what != ENG_SWEEP_RPM && what != ENG_SWEEP_WOB))
		return ENG_EINVAL;
	for (int i = 0; i < nvalues; i++)
		if (!isfinite(values[i]))
			return ENG_EINVAL;
	ss.npts = p->shape_points;
	ss.nvalues = nvalues;
	eng_campbell *c = ss.c = calloc(1, sizeof *c);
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
		if ((st = eng_modal_lateral(m, &q, ctl ? &sub : NULL, &r, &wh)) || (st = add_point(&ss, s, r, wh)))
			goto out;
		eng_modal_result_free(r);
		r = NULL;
		free(wh);
		wh = NULL;
		eng_control_progress(ctl, (double)(s + 1) / nvalues);
	}
	*out = ss.c;
	ss.c = NULL;
out:
	for (int t = 0; t < ss.ntr; t++)
		free(ss.tr[t].last_shape);
	free(ss.tr);
	eng_campbell_free(ss.c);
	eng_modal_result_free(r);
	free(wh);
	return st;
}
