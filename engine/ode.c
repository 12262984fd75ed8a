/* engine/ode.c: adaptive Runge-Kutta-Fehlberg 4(5) integration with embedded error
 * control and Hermite dense output (see ode.h for the method and the contracts). */
#include "ode.h"
#include "limits.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>

#define ODE_CHECK_EVERY 64  /* steps between cancel/deadline checks and progress reports */
#define ODE_SAFETY 0.9      /* step-size safety factor of the controller */
#define ODE_GROW_MAX 5.0    /* largest growth of h from one step to the next */
#define ODE_SHRINK_MIN 0.2  /* largest reduction of h after a rejection */
#define ODE_UNDERFLOW 1e-14 /* smallest step relative to max(|t|, |t1 - t0|) */

struct eng_ode_work {
	int n;
	double *k[6]; /* stages */
	double *ytmp; /* stage argument */
	double *y5;   /* trial 5th-order solution */
	double *err;  /* trial error estimate */
	double *f0;   /* f at the current point (first stage of the next step) */
	double *f1;   /* f at the end of an accepted step */
	double *yint; /* interpolated output */
	double *mem;
};

/* Fehlberg's coefficients (Hairer, Norsett & Wanner, table II.5.1). */
static const double C2 = 1.0 / 4, C3 = 3.0 / 8, C4 = 12.0 / 13, C5 = 1.0, C6 = 1.0 / 2;
static const double A21 = 1.0 / 4;
static const double A31 = 3.0 / 32, A32 = 9.0 / 32;
static const double A41 = 1932.0 / 2197, A42 = -7200.0 / 2197, A43 = 7296.0 / 2197;
static const double A51 = 439.0 / 216, A52 = -8.0, A53 = 3680.0 / 513, A54 = -845.0 / 4104;
static const double A61 = -8.0 / 27, A62 = 2.0, A63 = -3544.0 / 2565, A64 = 1859.0 / 4104,
		    A65 = -11.0 / 40;
/* 5th-order weights (carried solution) */
static const double B1 = 16.0 / 135, B3 = 6656.0 / 12825, B4 = 28561.0 / 56430, B5 = -9.0 / 50,
		    B6 = 2.0 / 55;
/* 4th-order weights minus 5th-order weights: the error estimate of the 4th-order solution */
static const double E1 = 25.0 / 216 - 16.0 / 135, E3 = 1408.0 / 2565 - 6656.0 / 12825,
		    E4 = 2197.0 / 4104 - 28561.0 / 56430, E5 = -1.0 / 5 + 9.0 / 50, E6 = -2.0 / 55;

eng_ode_opts eng_ode_opts_default(void)
{
	eng_ode_opts o = {.rtol = 1e-6,
			  .atol = 1e-9,
			  .atol_v = NULL,
			  .h0 = 0.0,
			  .hmax = 0.0,
			  .max_steps = ENG_ODE_DEFAULT_MAX_STEPS};
	return o;
}

eng_ode_work *eng_ode_work_alloc(int n)
{
	if (n < 1 || (size_t)n > ((size_t)-1) / (sizeof(double) * 16))
		return NULL;
	eng_ode_work *w = calloc(1, sizeof(*w));
	if (!w)
		return NULL;
	w->mem = calloc((size_t)n * 13, sizeof(double));
	if (!w->mem) {
		free(w);
		return NULL;
	}
	w->n = n;
	double *p = w->mem;
	for (int i = 0; i < 6; i++, p += n)
		w->k[i] = p;
	w->ytmp = p;
	p += n;
	w->y5 = p;
	p += n;
	w->err = p;
	p += n;
	w->f0 = p;
	p += n;
	w->f1 = p;
	p += n;
	w->yint = p;
	return w;
}

void eng_ode_work_free(eng_ode_work *w)
{
	if (!w)
		return;
	free(w->mem);
	free(w);
}

int eng_ode_rkf45_step(eng_ode_fn f, void *ctx, eng_ode_work *w, double t, const double *y,
		       const double *f0, double h, double *y5, double *err)
{
	int result = ENG_OK;
	int n = w->n;
	double **k = w->k, *yt = w->ytmp;

	if (f0) {
		for (int i = 0; i < n; i++)
			k[0][i] = f0[i];
	} else if ((result = f(ctx, t, y, k[0])) != ENG_OK) {
		goto out;
	}
	for (int i = 0; i < n; i++)
		yt[i] = y[i] + h * A21 * k[0][i];
	if ((result = f(ctx, t + C2 * h, yt, k[1])) != ENG_OK)
		goto out;
	for (int i = 0; i < n; i++)
		yt[i] = y[i] + h * (A31 * k[0][i] + A32 * k[1][i]);
	if ((result = f(ctx, t + C3 * h, yt, k[2])) != ENG_OK)
		goto out;
	for (int i = 0; i < n; i++)
		yt[i] = y[i] + h * (A41 * k[0][i] + A42 * k[1][i] + A43 * k[2][i]);
	if ((result = f(ctx, t + C4 * h, yt, k[3])) != ENG_OK)
		goto out;
	for (int i = 0; i < n; i++)
		yt[i] = y[i] + h * (A51 * k[0][i] + A52 * k[1][i] + A53 * k[2][i] + A54 * k[3][i]);
	if ((result = f(ctx, t + C5 * h, yt, k[4])) != ENG_OK)
		goto out;
	for (int i = 0; i < n; i++)
		yt[i] = y[i] + h * (A61 * k[0][i] + A62 * k[1][i] + A63 * k[2][i] + A64 * k[3][i] +
				    A65 * k[4][i]);
	if ((result = f(ctx, t + C6 * h, yt, k[5])) != ENG_OK)
		goto out;
	for (int i = 0; i < n; i++) {
		y5[i] = y[i] + h * (B1 * k[0][i] + B3 * k[2][i] + B4 * k[3][i] + B5 * k[4][i] +
				    B6 * k[5][i]);
		err[i] = h *
			 (E1 * k[0][i] + E3 * k[2][i] + E4 * k[3][i] + E5 * k[4][i] + E6 * k[5][i]);
	}
out:
	return result;
}

static double ode_atol(const eng_ode_opts *o, int i)
{
	return o->atol_v ? o->atol_v[i] : o->atol;
}

/* Largest scaled error component; +INFINITY when anything is not finite. */
static double ode_norm(const eng_ode_opts *o, int n, const double *y, const double *ynew,
		       const double *err)
{
	double m = 0.0;
	for (int i = 0; i < n; i++) {
		double sc = ode_atol(o, i) + o->rtol * fmax(fabs(y[i]), fabs(ynew[i]));
		double e = fabs(err[i]) / fmax(sc, DBL_MIN);
		if (!isfinite(e) || !isfinite(ynew[i]))
			return INFINITY;
		if (e > m)
			m = e;
	}
	return m;
}

/* RMS of v scaled by atol + rtol |y| (Hairer's starting-step rule). */
static double ode_rms(const eng_ode_opts *o, int n, const double *y, const double *v)
{
	double s = 0.0;
	for (int i = 0; i < n; i++) {
		double sc = fmax(ode_atol(o, i) + o->rtol * fabs(y[i]), DBL_MIN);
		s += (v[i] / sc) * (v[i] / sc);
	}
	return sqrt(s / n);
}

/* Hairer, Norsett & Wanner, sec. II.4: a first step from the size of y and of f and a
 * finite-difference estimate of f'. One extra evaluation of f. */
static int ode_first_step(eng_ode_fn f, void *ctx, eng_ode_work *w, const eng_ode_opts *o,
			  double t0, const double *y0, double span, double *h, long *nfev)
{
	int n = w->n;
	double d0 = ode_rms(o, n, y0, y0), d1 = ode_rms(o, n, y0, w->f0);
	double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
	h0 = fmin(h0, span);
	for (int i = 0; i < n; i++)
		w->ytmp[i] = y0[i] + h0 * w->f0[i];
	int result = f(ctx, t0 + h0, w->ytmp, w->f1);
	(*nfev)++;
	if (result != ENG_OK)
		return result;
	for (int i = 0; i < n; i++)
		w->yint[i] = (w->f1[i] - w->f0[i]) / h0;
	double d2 = ode_rms(o, n, y0, w->yint);
	double dm = fmax(d1, d2);
	double h1 = dm <= 1e-15 ? fmax(1e-6, h0 * 1e-3) : pow(0.01 / dm, 0.2);
	*h = fmin(100.0 * h0, h1);
	return ENG_OK;
}

/* Cubic Hermite interpolant on [ta, ta + h] of (ya, fa) and (yb, fb), at tau. */
static void ode_hermite(int n, double ta, double h, const double *ya, const double *fa,
			const double *yb, const double *fb, double tau, double *out)
{
	double s = (tau - ta) / h, s2 = s * s, s3 = s2 * s;
	double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2,
	       h11 = s3 - s2;
	for (int i = 0; i < n; i++)
		out[i] = h00 * ya[i] + h10 * h * fa[i] + h01 * yb[i] + h11 * h * fb[i];
}

/* Output time k: tout[k], or the uniform grid when tout is NULL. */
static double ode_tout(const double *tout, int nout, double t0, double t1, int k)
{
	if (tout)
		return tout[k];
	return k == nout - 1 ? t1 : t0 + (t1 - t0) * ((double)k / (nout - 1));
}

static int ode_check_args(eng_ode_fn f, int n, double t0, double t1, const double *y,
			  const eng_ode_opts *o, const eng_ode_work *w, const double *tout,
			  int nout)
{
	if (!f || !y || !o || !w || w->n != n || !isfinite(t0) || !isfinite(t1) || !(t1 > t0))
		return ENG_EINVAL;
	if (!(o->rtol >= 0.0) || !isfinite(o->rtol) || o->max_steps < 1 || !(o->h0 >= 0.0) ||
	    !isfinite(o->h0) || !(o->hmax >= 0.0) || !isfinite(o->hmax))
		return ENG_EINVAL;
	int any_atol = 0;
	for (int i = 0; i < n; i++) {
		double a = ode_atol(o, i);
		if (!(a >= 0.0) || !isfinite(a) || !isfinite(y[i]))
			return ENG_EINVAL;
		any_atol |= a > 0.0;
	}
	if (!any_atol && o->rtol == 0.0)
		return ENG_EINVAL;
	if (nout < 0 || (nout == 1 && !tout))
		return ENG_EINVAL;
	if (!tout)
		return ENG_OK;
	for (int j = 0; j < nout; j++)
		if (!(tout[j] >= t0 && tout[j] <= t1) || (j > 0 && !(tout[j] > tout[j - 1])))
			return ENG_EINVAL;
	return ENG_OK;
}

int eng_ode_rkf45(eng_ode_fn f, void *ctx, int n, double t0, double t1, double *y,
		  const eng_ode_opts *opts, eng_ode_work *w, const double *tout, int nout,
		  eng_ode_observer obs, void *obs_ctx, const eng_control *ctl, eng_ode_stats *stats)
{
	eng_ode_stats st = {0};
	int result = ode_check_args(f, n, t0, t1, y, opts, w, tout, nout);
	if (result != ENG_OK)
		goto out;

	double span = t1 - t0, t = t0, h;
	double hmax = opts->hmax > 0.0 ? fmin(opts->hmax, span) : span;
	int j = 0, rejected = 0;
	long steps = 0;
	st.t_reached = t0;

	if ((result = f(ctx, t0, y, w->f0)) != ENG_OK)
		goto out;
	st.nfev++;
	if (opts->h0 > 0.0) {
		h = opts->h0;
	} else if ((result = ode_first_step(f, ctx, w, opts, t0, y, span, &h, &st.nfev)) !=
		   ENG_OK) {
		goto out;
	}
	h = fmin(h, hmax);
	/* output requested exactly at t0 */
	for (; j < nout && ode_tout(tout, nout, t0, t1, j) <= t0; j++)
		if (obs && (result = obs(obs_ctx, j, t0, y)) != ENG_OK)
			goto out;

	while (t < t1) {
		if (steps >= opts->max_steps) {
			result = ENG_EMAXITER;
			goto out;
		}
		if (steps % ODE_CHECK_EVERY == 0) {
			if ((result = eng_control_check(ctl)) != ENG_OK)
				goto out;
			eng_control_progress(ctl, (t - t0) / span);
		}
		steps++;
		double hh = fmin(h, hmax);
		int last = 0;
		/* land on t1 exactly; avoid a sliver of a last step */
		if (t + 1.01 * hh >= t1) {
			hh = t1 - t;
			last = 1;
		}
		if (!(hh > ODE_UNDERFLOW * fmax(fabs(t), span))) {
			result = ENG_EMAXITER; /* step size underflow */
			goto out;
		}
		if ((result = eng_ode_rkf45_step(f, ctx, w, t, y, w->f0, hh, w->y5, w->err)) !=
		    ENG_OK)
			goto out;
		st.nfev += 5;
		double norm = ode_norm(opts, n, y, w->y5, w->err);
		if (norm > 1.0) {
			/* rejected: retry with a smaller step, never larger than 1/5 below */
			double fac = isfinite(norm)
					     ? fmax(ODE_SHRINK_MIN, ODE_SAFETY * pow(norm, -0.2))
					     : ODE_SHRINK_MIN;
			h = hh * fac;
			rejected = 1;
			st.nreject++;
			continue;
		}
		double tnew = last ? t1 : t + hh;
		if ((result = f(ctx, tnew, w->y5, w->f1)) != ENG_OK)
			goto out;
		st.nfev++;
		for (double tj; j < nout && (tj = ode_tout(tout, nout, t0, t1, j)) <= tnew; j++) {
			const double *yo = w->y5;
			if (tj < tnew) {
				ode_hermite(n, t, tnew - t, y, w->f0, w->y5, w->f1, tj, w->yint);
				yo = w->yint;
			}
			if (obs && (result = obs(obs_ctx, j, tj, yo)) != ENG_OK)
				goto out;
		}
		if (nout == 0 && obs &&
		    (result = obs(obs_ctx, (int)st.naccept, tnew, w->y5)) != ENG_OK)
			goto out;
		for (int i = 0; i < n; i++) {
			y[i] = w->y5[i];
			w->f0[i] = w->f1[i];
		}
		t = tnew;
		st.naccept++;
		st.hlast = hh;
		if (hh > st.hbig)
			st.hbig = hh;
		st.t_reached = t;
		if (norm > st.max_norm)
			st.max_norm = norm;
		double fac = norm == 0.0 ? ODE_GROW_MAX
					 : fmin(ODE_GROW_MAX,
						fmax(ODE_SHRINK_MIN, ODE_SAFETY * pow(norm, -0.2)));
		if (rejected && fac > 1.0)
			fac = 1.0; /* no growth right after a rejection */
		rejected = 0;
		/* a step shortened to land on t1 says nothing about the next one */
		h = last ? h : hh * fac;
	}
	eng_control_progress(ctl, 1.0);
out:
	if (stats)
		*stats = st;
	return result;
}
