/* engine/hht.c: the Hilber-Hughes-Taylor alpha method of thesis sec. 6.2.2 (eq. 6.4-6.6) with
 * Newton-Raphson iterations on banded LU and automatic step-size control (hht.h). */
#include "hht.h"
#include "limits.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define HHT_GROW_MAX   2.0 /* largest step growth after an accepted step */
#define HHT_SHRINK_MIN 0.2 /* smallest step factor after a rejected one */
#define HHT_SAFETY     0.9
#define HHT_NEWTON_CUT 0.25 /* step factor after a failed Newton iteration */
#define HHT_CAP_FAIL   0.9  /* after a Newton failure the step stays below 0.7 of the failed one, */
#define HHT_CAP_RELAX  1.01 /* a cap that relaxes by 5% per accepted step */

struct eng_hht_work {
	int n, kl, ku;
	eng_band S; /* the iteration matrix of eq. 6.6 and its LU */
	double *qt, *vt, *at, *r, *fnew; /* trial state of a step */
	double *qb, *vb, *ab, *fb;	 /* the state at the start of a step (run) */
};

eng_hht_opts eng_hht_opts_default(void)
{
	eng_hht_opts o = {0};
	o.alpha = 0.1;
	o.adaptive = 1;
	o.rtol = 1e-4;
	o.atol = 1e-8;
	o.max_newton = ENG_HHT_DEFAULT_MAX_NEWTON;
	o.newton_tol = 1e-3;
	o.max_steps = ENG_HHT_DEFAULT_MAX_STEPS;
	return o;
}

eng_hht_work *eng_hht_work_alloc(int n, int kl, int ku)
{
	if (n < 1 || kl < 0 || ku < 0)
		return NULL;
	eng_hht_work *w = calloc(1, sizeof(*w));
	if (!w)
		return NULL;
	w->n = n;
	w->kl = kl;
	w->ku = ku;
	size_t sz = sizeof(double) * (size_t)n;
	double **v[] = {&w->qt, &w->vt, &w->at, &w->r, &w->fnew, &w->qb, &w->vb, &w->ab, &w->fb};
	int ok = eng_band_alloc(&w->S, n, kl, ku) == ENG_OK;
	for (size_t i = 0; i < sizeof(v) / sizeof(v[0]); i++)
		ok = ok && (*v[i] = malloc(sz)) != NULL;
	if (!ok) {
		eng_hht_work_free(w);
		return NULL;
	}
	return w;
}

void eng_hht_work_free(eng_hht_work *w)
{
	if (!w)
		return;
	eng_band_free(&w->S);
	double *v[] = {w->qt, w->vt, w->at, w->r, w->fnew, w->qb, w->vb, w->ab, w->fb};
	for (size_t i = 0; i < sizeof(v) / sizeof(v[0]); i++)
		free(v[i]);
	free(w);
}

static int opts_ok(const eng_hht_opts *o)
{
	return o && isfinite(o->alpha) && o->alpha >= 0 && o->alpha <= 1.0 / 3.0 + 1e-12 && isfinite(o->h0) &&
	       o->h0 > 0 && isfinite(o->hmin) && o->hmin >= 0 && isfinite(o->hmax) && o->hmax >= 0 &&
	       isfinite(o->rtol) && o->rtol >= 0 && isfinite(o->atol) && o->atol >= 0 && o->max_newton >= 1 &&
	       isfinite(o->newton_tol) && o->newton_tol > 0 && o->max_steps > 0;
}

/* The weight of dof i in the error norms: atol_i + rtol max(|x_i|, |y_i|); never zero. */
static double weight(const eng_hht_opts *o, int i, double x, double y)
{
	double a = o->atol_v ? o->atol_v[i] : o->atol;
	double s = a + o->rtol * fmax(fabs(x), fabs(y));
	return s > 0 ? s : 1e-300;
}

/* Solves S x = r in place (r becomes x) by banded LU, without LAPACKE's NaN scan of the
 * band (13% of a whirl run's time): the caller has checked r, and a non-finite S shows up
 * as a non-finite solution, which the Newton loop rejects. */
static int band_solve(eng_hht_work *w)
{
	int result = eng_band_lu(&w->S);
	return result == ENG_OK ? eng_band_lu_solve(&w->S, w->r) : result;
}

static int all_finite(const double *x, int n)
{
	for (int i = 0; i < n; i++)
		if (!isfinite(x[i]))
			return 0;
	return 1;
}

int eng_hht_step(eng_hht_fn f, void *ctx, const eng_band *M, const unsigned char *held, double t, double h,
		 double *q, double *v, double *a, double *fn, const eng_hht_opts *o, eng_hht_work *w,
		 int *iters, double *err)
{
	int result = ENG_OK, n = w->n;
	*iters = 0;
	if (!opts_ok(o) || !(h > 0) || !isfinite(h) || M->n != n || M->kl > w->kl || M->ku > w->ku) {
		result = ENG_EINVAL;
		goto out;
	}
	double al = o->alpha, ga = 0.5 + al, be = 0.25 * (1 + al) * (1 + al);
	double cm = 1.0 / (be * h * h), cv = ga / (be * h);
	/* predictor: a_{n+1} = a_n in eq. 6.4 */
	for (int i = 0; i < n; i++) {
		w->at[i] = a[i];
		w->vt[i] = v[i] + h * a[i];
		w->qt[i] = q[i] + h * v[i] + 0.5 * h * h * a[i];
		if (held && held[i])
			w->at[i] = w->vt[i] = w->qt[i] = 0.0;
	}
	int converged = 0;
	for (int it = 1; it <= o->max_newton && !converged; it++) {
		*iters = it;
		eng_band_zero(&w->S);
		/* eq. 6.6: S = M / (beta h^2) + (1 - alpha) (K + gamma / (beta h) C) */
		if ((result = f(ctx, t + h, w->qt, w->vt, w->fnew, 1.0 - al, (1.0 - al) * cv, &w->S)) !=
		    ENG_OK)
			goto out;
		if ((result = eng_band_axpy(&w->S, cm, M)) != ENG_OK)
			goto out;
		/* eq. 6.5: residual of the averaged equilibrium */
		eng_band_mv(M, w->at, w->r);
		for (int i = 0; i < n; i++) {
			w->r[i] = -(w->r[i] + (1.0 - al) * w->fnew[i] + al * fn[i]);
			if (held && held[i])
				w->r[i] = 0.0;
		}
		if (!all_finite(w->r, n)) {
			result = ENG_EMAXITER;
			goto out;
		}
		eng_band_hold(&w->S, held);
		if ((result = band_solve(w)) != ENG_OK) {
			if (result == ENG_ESING)
				result = ENG_EMAXITER; /* a smaller step may cure it */
			goto out;
		}
		double norm = 0.0;
		for (int i = 0; i < n; i++) {
			double dq = w->r[i];
			w->qt[i] += dq;
			w->vt[i] += cv * dq;
			w->at[i] += cm * dq;
			double s = fabs(dq) / weight(o, i, q[i], w->qt[i]);
			if (!(s <= norm))
				norm = s; /* NaN propagates */
		}
		if (!isfinite(norm)) {
			result = ENG_EMAXITER;
			goto out;
		}
		converged = norm <= o->newton_tol;
	}
	if (!converged) {
		result = ENG_EMAXITER;
		goto out;
	}
	if ((result = f(ctx, t + h, w->qt, w->vt, w->fnew, 0.0, 0.0, NULL)) != ENG_OK)
		goto out;
	/* local error: Newmark displacement against its third-order Taylor expansion */
	double e = 0.0, c3 = (be - 1.0 / 6.0) * h * h;
	for (int i = 0; i < n; i++) {
		double s = fabs(c3 * (w->at[i] - a[i])) / weight(o, i, q[i], w->qt[i]);
		if (s > e)
			e = s;
	}
	*err = e;
	memcpy(q, w->qt, sizeof(double) * (size_t)n);
	memcpy(v, w->vt, sizeof(double) * (size_t)n);
	memcpy(a, w->at, sizeof(double) * (size_t)n);
	memcpy(fn, w->fnew, sizeof(double) * (size_t)n);
out:
	return result;
}

/* The initial acceleration: M a0 = -f(t0, q0, v0) on the free dofs; fn gets f(t0, q0, v0),
 * *nfev counts the evaluation. */
static int initial_acceleration(eng_hht_fn f, void *ctx, const eng_band *M, const unsigned char *held, double t0,
				const double *q, const double *v, eng_hht_work *w, double *acc, double *fn,
				long *nfev)
{
	int result, n = w->n;
	if ((result = f(ctx, t0, q, v, fn, 0.0, 0.0, NULL)) != ENG_OK)
		goto out;
	++*nfev;
	eng_band_zero(&w->S);
	eng_band_axpy(&w->S, 1.0, M);
	for (int i = 0; i < n; i++)
		w->r[i] = held && held[i] ? 0.0 : -fn[i];
	eng_band_hold(&w->S, held);
	if ((result = band_solve(w)) != ENG_OK)
		goto out;
	memcpy(acc, w->r, sizeof(double) * (size_t)n);
out:
	return result;
}

/* The step after an accepted one of size hh with error err (adaptive: the controller's
 * (0.9 / err)^(1/3) within [0.2, 2]; else the fixed h0). */
static double next_step(const eng_hht_opts *o, double hh, double err)
{
	if (!o->adaptive)
		return o->h0;
	return hh * (err > 0 ? fmin(HHT_GROW_MAX, fmax(HHT_SHRINK_MIN, HHT_SAFETY * pow(err, -1.0 / 3.0)))
			     : HHT_GROW_MAX);
}

/* Books an accepted step of size hh ending at t. */
static void count_accepted(eng_hht_stats *st, double hh, double t)
{
	st->naccept++;
	st->hlast = hh;
	st->t_reached = t;
	if (hh < st->hmin_used)
		st->hmin_used = hh;
	if (hh > st->hmax_used)
		st->hmax_used = hh;
}

/* Puts the state saved at the start of a step back (a rejected step). */
static void restore(const eng_hht_work *w, double *q, double *v, double *acc, double *fn)
{
	size_t sz = sizeof(double) * (size_t)w->n;
	memcpy(q, w->qb, sz);
	memcpy(v, w->vb, sz);
	memcpy(acc, w->ab, sz);
	memcpy(fn, w->fb, sz);
}

int eng_hht_run(eng_hht_fn f, void *ctx, const eng_band *M, const unsigned char *held, double t0, double t1,
		double *q, double *v, double *a, const eng_hht_opts *o, eng_hht_work *w, eng_hht_observer obs,
		void *obs_ctx, const eng_control *ctl, eng_hht_stats *stats)
{
	int result = ENG_OK, n = w ? w->n : 0;
	eng_hht_stats st = {0};
	double *acc = NULL, *fn = NULL;
	st.t_reached = t0;
	if (!f || !M || !q || !v || !w || !opts_ok(o) || !isfinite(t0) || !isfinite(t1) || !(t1 > t0) ||
	    M->n != n || M->kl > w->kl || M->ku > w->ku || !all_finite(q, n) || !all_finite(v, n)) {
		result = ENG_EINVAL;
		goto out;
	}
	acc = malloc(sizeof(double) * (size_t)n);
	fn = malloc(sizeof(double) * (size_t)n);
	if (!acc || !fn) {
		result = ENG_ENOMEM;
		goto out;
	}
	if ((result = initial_acceleration(f, ctx, M, held, t0, q, v, w, acc, fn, &st.nfev)) != ENG_OK)
		goto out;
	double span = t1 - t0, hmin = o->hmin > 0 ? o->hmin : 1e-12 * span;
	double hmax = o->hmax > 0 ? o->hmax : span, h = fmin(o->h0, hmax), t = t0;
	st.hmin_used = INFINITY;
	long attempts = 0;
	double cap = INFINITY; /* Newton's radius of convergence, learnt from failures */
	while (t < t1) {
		if (++attempts > o->max_steps) {
			result = ENG_EMAXITER;
			goto out;
		}
		if ((result = eng_control_check(ctl)) != ENG_OK)
			goto out;
		double hh = fmin(fmin(h, hmax), cap);
		if (t + hh >= t1 - 1e-12 * span)
			hh = t1 - t;
		size_t sz = sizeof(double) * (size_t)n;
		memcpy(w->qb, q, sz);
		memcpy(w->vb, v, sz);
		memcpy(w->ab, acc, sz);
		memcpy(w->fb, fn, sz);
		int iters;
		double err = 0.0;
		int s = eng_hht_step(f, ctx, M, held, t, hh, q, v, acc, fn, o, w, &iters, &err);
		st.nnewton += iters;
		st.nfev += iters;
		if (s == ENG_EMAXITER) {
			st.nfail++;
			st.nreject++;
			h = HHT_NEWTON_CUT * hh;
			cap = HHT_CAP_FAIL * hh;
			if (h < hmin) {
				result = ENG_EMAXITER;
				goto out;
			}
			continue;
		}
		if (s != ENG_OK) {
			result = s;
			goto out;
		}
		st.nfev++;
		if (o->adaptive && err > 1.0) {
			restore(w, q, v, acc, fn);
			st.nreject++;
			h = hh * fmax(HHT_SHRINK_MIN, HHT_SAFETY * pow(err, -1.0 / 3.0));
			if (h < hmin) {
				result = ENG_EMAXITER;
				goto out;
			}
			continue;
		}
		if (obs) {
			eng_hht_point p0 = {t, w->qb, w->vb, w->ab}, p1 = {t + hh, q, v, acc};
			if ((result = obs(obs_ctx, &p0, &p1)) != ENG_OK)
				goto out;
		}
		t = hh == t1 - t ? t1 : t + hh;
		count_accepted(&st, hh, t);
		cap *= HHT_CAP_RELAX;
		if ((st.naccept & 63) == 0)
			eng_control_progress(ctl, (t - t0) / span);
		h = next_step(o, hh, err);
	}
	eng_control_progress(ctl, 1.0);
	if (a)
		memcpy(a, acc, sizeof(double) * (size_t)n);
out:
	if (!isfinite(st.hmin_used))
		st.hmin_used = 0.0;
	if (stats)
		*stats = st;
	free(acc);
	free(fn);
	return result;
}
