/* tests/engine/test_ode.c: the adaptive Runge-Kutta-Fehlberg 4(5) integrator against
 * ODEs with closed-form solutions: the order of the pair, the error estimate, the local
 * error of every accepted step against its tolerance, global errors, output, control. */
#include <math.h>
#include <stdlib.h>

#include "check.h"
#include "ode.h"

/* ---- the problems ------------------------------------------------------------------- */
typedef struct {
	double lambda;
} expo;

static int f_expo(void *ctx, double t, const double *y, double *d)
{
	(void)t;
	d[0] = ((const expo *)ctx)->lambda * y[0];
	return ENG_OK;
}

/* x'' = -w^2 x as y = (x, x') */
static const double HW = 2.385;
static int f_harm(void *ctx, double t, const double *y, double *d)
{
	(void)ctx;
	(void)t;
	d[0] = y[1];
	d[1] = -HW * HW * y[0];
	return ENG_OK;
}

static void harm_exact(double x0, double v0, double t, double *x, double *v)
{
	*x = x0 * cos(HW * t) + v0 / HW * sin(HW * t);
	*v = -x0 * HW * sin(HW * t) + v0 * cos(HW * t);
}

/* Overdamped oscillator x'' + 2 z w x' + w^2 x = 0, z = 20: eigenvalues -0.0597 and
 * -286 (w = 3.577), a stiffness ratio near 5000 that an explicit method must follow with
 * steps limited by stability. Exact: x = a e^{s1 t} + b e^{s2 t}. */
static const double DW = 3.577, DZ = 20.0;
static int f_damped(void *ctx, double t, const double *y, double *d)
{
	(void)ctx;
	(void)t;
	d[0] = y[1];
	d[1] = -2 * DZ * DW * y[1] - DW * DW * y[0];
	return ENG_OK;
}

/* Prothero-Robinson: y' = -L (y - cos t) - sin t, y = cos t + (y0 - 1) e^{-L t}. */
static const double PL = 517.3;
static int f_pr(void *ctx, double t, const double *y, double *d)
{
	(void)ctx;
	d[0] = -PL * (y[0] - cos(t)) - sin(t);
	return ENG_OK;
}

/* y' = y^2, y(0) = 1: blows up at t = 1 */
static int f_blow(void *ctx, double t, const double *y, double *d)
{
	(void)ctx;
	(void)t;
	d[0] = y[0] * y[0];
	return ENG_OK;
}

/* ---- observers ---------------------------------------------------------------------- */
/* Per accepted step: the true local error of the step, from the previous accepted state
 * propagated exactly, against the per-step tolerance atol + rtol max(|y_prev|, |y|). The
 * propagator is the exact flow of the linear problem. */
typedef struct {
	int which; /* 0 expo, 1 harmonic, 2 damped */
	double lambda;
	double rtol, atol;
	double tprev, yprev[2];
	double worst; /* largest (true local error) / (tolerance) over steps and components */
	long nsteps;
} step_audit;

static void damped_flow(double x0, double v0, double h, double *x, double *v)
{
	double s1 = -DW * (DZ - sqrt(DZ * DZ - 1)), s2 = -DW * (DZ + sqrt(DZ * DZ - 1));
	/* x = a e^{s1 t} + b e^{s2 t}; a + b = x0, s1 a + s2 b = v0 */
	double b = (v0 - s1 * x0) / (s2 - s1), a = x0 - b;
	*x = a * exp(s1 * h) + b * exp(s2 * h);
	*v = a * s1 * exp(s1 * h) + b * s2 * exp(s2 * h);
}

static int obs_audit(void *ctx, int k, double t, const double *y)
{
	step_audit *a = ctx;
	double h = t - a->tprev, ex[2];
	int n = a->which == 0 ? 1 : 2;
	if (a->which == 0)
		ex[0] = a->yprev[0] * exp(a->lambda * h);
	else if (a->which == 1)
		harm_exact(a->yprev[0], a->yprev[1], h, &ex[0], &ex[1]);
	else
		damped_flow(a->yprev[0], a->yprev[1], h, &ex[0], &ex[1]);
	for (int i = 0; i < n; i++) {
		double tol = a->atol + a->rtol * fmax(fabs(a->yprev[i]), fabs(y[i]));
		double r = fabs(y[i] - ex[i]) / tol;
		if (r > a->worst)
			a->worst = r;
		a->yprev[i] = y[i];
	}
	a->tprev = t;
	a->nsteps = k + 1;
	return ENG_OK;
}

/* Output observer: the largest error against the exact harmonic solution at tout. */
typedef struct {
	double x0, v0;
	double worst;
	int count;
	double last_t;
} out_audit;

static int obs_harm_out(void *ctx, int k, double t, const double *y)
{
	out_audit *o = ctx;
	double x, v;
	harm_exact(o->x0, o->v0, t, &x, &v);
	double e = fmax(fabs(y[0] - x), fabs(y[1] - v) / HW);
	if (e > o->worst)
		o->worst = e;
	if (k != o->count)
		o->worst = INFINITY; /* out of order */
	o->count++;
	o->last_t = t;
	return ENG_OK;
}

static int obs_stop(void *ctx, int k, double t, const double *y)
{
	(void)ctx;
	(void)t;
	(void)y;
	return k >= 3 ? ENG_ERANGE : ENG_OK;
}

/* ---- tests -------------------------------------------------------------------------- */
static void test_pair_order(void)
{
	/* One step of y' = y from y = 1: the 5th-order solution's local error is O(h^6), the
	 * estimate (4th minus 5th) matches the 4th-order solution's true error to O(h),
	 * halving h divides them by about 2^6 = 64 and 2^5 = 32. Ranges allow the next
	 * terms of the expansions at these h. */
	eng_ode_work *w = eng_ode_work_alloc(1);
	expo e = {1.0};
	double y0 = 1.0, e5[2], e4[2], est[2];
	for (int m = 0; m < 2; m++) {
		double h = 0.1 / (1 << m), y5, err;
		eng_ode_rkf45_step(f_expo, &e, w, 0.0, &y0, NULL, h, &y5, &err);
		double ex = exp(h);
		e5[m] = fabs(y5 - ex);
		e4[m] = fabs(y5 + err - ex);
		est[m] = fabs(err);
	}
	double r5 = e5[0] / e5[1], r4 = e4[0] / e4[1];
	CHECK(r5 > 50 && r5 < 80,
	      "5th-order solution: local error ratio for h/2 is %.1f (expect ~64)", r5);
	CHECK(r4 > 26 && r4 < 38,
	      "4th-order solution: local error ratio for h/2 is %.1f (expect ~32)", r4);
	CHECK_REL(est[1], e4[1], 0.05,
		  "error estimate equals the 4th-order true local error (h=0.05)");
	CHECK(e5[1] < 0.1 * e4[1],
	      "carried 5th-order solution is far more accurate than the estimate says");
	eng_ode_work_free(w);
}

static void test_exponential(void)
{
	/* Every accepted step must meet atol + rtol |y| with its true local error (the bound
	 * the controller enforces on the 4th-order estimate, which bounds the carried 5th-
	 * order solution's error from above); the global relative error of a decaying or
	 * growing exponential is at most the sum of the local ones, <= naccept * rtol. */
	const double lambdas[2] = {-1.7, 0.93};
	for (int c = 0; c < 2; c++) {
		expo e = {lambdas[c]};
		eng_ode_opts o = eng_ode_opts_default();
		o.rtol = 1e-8;
		o.atol = 1e-14;
		eng_ode_work *w = eng_ode_work_alloc(1);
		step_audit a = {.which = 0,
				.lambda = e.lambda,
				.rtol = o.rtol,
				.atol = o.atol,
				.tprev = 0.0,
				.yprev = {1.2345}};
		double y = 1.2345;
		eng_ode_stats st;
		int s = eng_ode_rkf45(f_expo, &e, 1, 0.0, 3.0, &y, &o, w, NULL, 0, obs_audit, &a,
				      NULL, &st);
		double ex = 1.2345 * exp(3.0 * e.lambda), rel = fabs(y - ex) / ex;
		CHECK(s == ENG_OK, "exponential lambda=%g: status %d", e.lambda, s);
		CHECK(a.worst <= 1.0,
		      "exponential lambda=%g: every step's true local error within tolerance "
		      "(worst %.3f of it)",
		      e.lambda, a.worst);
		CHECK(rel <= st.naccept * o.rtol,
		      "exponential lambda=%g: global rel error %.2e <= naccept*rtol = %.2e",
		      e.lambda, rel, st.naccept * o.rtol);
		CHECK(st.max_norm <= 1.0 && st.naccept == a.nsteps &&
			      st.nfev == 6 * st.naccept + 5 * st.nreject + 2,
		      "exponential lambda=%g: counters consistent (%ld accepted, %ld rejected, %ld "
		      "f)",
		      e.lambda, st.naccept, st.nreject, st.nfev);
		eng_ode_work_free(w);
	}
}

static void test_harmonic(void)
{
	/* Over 8 s (3 periods) the oscillator neither damps nor amplifies errors, so the
	 * global error is at most the sum of the local errors: <= naccept * (atol + rtol*A)
	 * with A = amplitude. Tolerance proportionality: with tol 1000x smaller the global
	 * error must drop at least 300x (with local extrapolation, error ~ tol^(6/5)). */
	double x0 = 1.3, v0 = 0.7, A = sqrt(x0 * x0 + v0 * v0 / (HW * HW)) * HW;
	double gerr[2];
	long nacc[2];
	for (int c = 0; c < 2; c++) {
		eng_ode_opts o = eng_ode_opts_default();
		o.rtol = c == 0 ? 1e-6 : 1e-9;
		o.atol = o.rtol * 1e-3;
		eng_ode_work *w = eng_ode_work_alloc(2);
		step_audit a = {.which = 1,
				.rtol = o.rtol,
				.atol = o.atol,
				.tprev = 0.0,
				.yprev = {x0, v0}};
		double y[2] = {x0, v0}, x, v;
		eng_ode_stats st;
		int s = eng_ode_rkf45(f_harm, NULL, 2, 0.0, 8.0, y, &o, w, NULL, 0, obs_audit, &a,
				      NULL, &st);
		harm_exact(x0, v0, 8.0, &x, &v);
		gerr[c] = fmax(fabs(y[0] - x), fabs(y[1] - v) / HW);
		nacc[c] = st.naccept;
		CHECK(s == ENG_OK && a.worst <= 1.0,
		      "harmonic rtol=%g: every step's true local error within tolerance (worst "
		      "%.3f)",
		      o.rtol, a.worst);
		CHECK(gerr[c] <= st.naccept * (o.atol + o.rtol * A),
		      "harmonic rtol=%g: global error %.2e <= naccept*tol = %.2e", o.rtol, gerr[c],
		      st.naccept * (o.atol + o.rtol * A));
		eng_ode_work_free(w);
	}
	CHECK(gerr[0] / gerr[1] >= 300.0,
	      "harmonic: tolerance proportionality, error ratio %.0f for tol ratio 1000",
	      gerr[0] / gerr[1]);
	/* a 5th-order step-size law: steps grow as tol^(-1/5) (1000^(1/5) = 3.98) */
	double sr = (double)nacc[1] / nacc[0];
	CHECK(sr > 3.0 && sr < 5.5,
	      "harmonic: step count ratio %.2f for tol ratio 1000 (expect ~4)", sr);
}

/* Per accepted step: the largest step size. */
static int obs_hmax(void *ctx, int k, double t, const double *y)
{
	double *a = ctx; /* a[0] previous t, a[1] largest h */
	(void)k;
	(void)y;
	if (t - a[0] > a[1])
		a[1] = t - a[0];
	a[0] = t;
	return ENG_OK;
}

static void test_output(void)
{
	/* Dense output by cubic Hermite interpolation: on a step of size h its error is at
	 * most h^4/384 max|y''''| (the Hermite remainder) plus the error of the step's end
	 * values, and max|x''''| = w^4 X (X the amplitude of x; the scaled velocity v/w
	 * has the same bound). h is the largest step of the same run, observed per step. */
	eng_ode_opts o = eng_ode_opts_default();
	o.rtol = 1e-9;
	o.atol = 1e-12;
	eng_ode_work *w = eng_ode_work_alloc(2);
	double y[2] = {1.3, 0.7}, hm[2] = {0.0, 0.0};
	eng_ode_rkf45(f_harm, NULL, 2, 0.0, 8.0, y, &o, w, NULL, 0, obs_hmax, hm, NULL, NULL);
	double X = sqrt(1.3 * 1.3 + 0.7 * 0.7 / (HW * HW));
	/* + 1e-8: the nodes' own global error at this tolerance (test_harmonic) */
	double bound = pow(hm[1], 4) / 384 * pow(HW, 4) * X + 1e-8;
	double tout[401];
	for (int k = 0; k <= 400; k++)
		tout[k] = 8.0 * k / 400;
	out_audit oa = {1.3, 0.7, 0.0, 0, 0.0};
	y[0] = 1.3;
	y[1] = 0.7;
	int s = eng_ode_rkf45(f_harm, NULL, 2, 0.0, 8.0, y, &o, w, tout, 401, obs_harm_out, &oa,
			      NULL, NULL);
	CHECK(s == ENG_OK && oa.count == 401 && oa.last_t == 8.0,
	      "output: all 401 times delivered in order, last at t1");
	CHECK(oa.worst <= bound,
	      "output: interpolated state error %.2e <= Hermite bound %.2e (h %.4f)", oa.worst,
	      bound, hm[1]);
	eng_ode_work_free(w);
}

static void test_stiffish(void)
{
	/* Overdamped oscillator over 20 s: the fast mode (-286 1/s) dies in 0.02 s, then an
	 * explicit method is held by stability, not accuracy: h <= ~3/286, about 2000 steps
	 * over 20 s. The controller must stay stable (no blow-up, bounded rejections) and
	 * every step must still meet its tolerance. Global error bound as for the harmonic
	 * case (the flow contracts, errors do not grow). */
	eng_ode_opts o = eng_ode_opts_default();
	o.rtol = 1e-7;
	o.atol = 1e-10;
	eng_ode_work *w = eng_ode_work_alloc(2);
	double x0 = 0.8765, v0 = -3.21;
	step_audit a = {
		.which = 2, .rtol = o.rtol, .atol = o.atol, .tprev = 0.0, .yprev = {x0, v0}};
	double y[2] = {x0, v0}, x, v;
	eng_ode_stats st;
	int s = eng_ode_rkf45(f_damped, NULL, 2, 0.0, 20.0, y, &o, w, NULL, 0, obs_audit, &a, NULL,
			      &st);
	damped_flow(x0, v0, 20.0, &x, &v);
	double ge = fmax(fabs(y[0] - x), fabs(y[1] - v));
	CHECK(s == ENG_OK && a.worst <= 1.0,
	      "damped stiff-ish: every step within tolerance (worst %.3f)", a.worst);
	CHECK(ge <= st.naccept * (o.atol + o.rtol * 3.3),
	      "damped stiff-ish: global error %.2e <= naccept*tol", ge);
	CHECK(st.naccept < 6000 && st.nreject < st.naccept / 2,
	      "damped stiff-ish: stability-limited steps, %ld accepted, %ld rejected", st.naccept,
	      st.nreject);
	eng_ode_work_free(w);

	/* Prothero-Robinson, L = 517.3: y = cos t + e^{-L t}; the error after the transient
	 * stays at the tolerance level relative to |y| <= 2. */
	w = eng_ode_work_alloc(1);
	double yp = 2.0;
	s = eng_ode_rkf45(f_pr, NULL, 1, 0.0, 10.0, &yp, &o, w, NULL, 0, NULL, NULL, NULL, &st);
	double ex = cos(10.0) + exp(-PL * 10.0);
	CHECK(s == ENG_OK && fabs(yp - ex) <= 100 * (o.atol + o.rtol),
	      "Prothero-Robinson L=517: error %.2e <= 100 tol (%ld steps)", fabs(yp - ex),
	      st.naccept);
	eng_ode_work_free(w);
}

static void test_control(void)
{
	eng_ode_opts o = eng_ode_opts_default();
	eng_ode_work *w = eng_ode_work_alloc(2);
	double y[2] = {1.0, 0.0};
	volatile int cancel = 1;
	eng_control ctl = {.cancel = &cancel};
	int s = eng_ode_rkf45(f_harm, NULL, 2, 0.0, 5.0, y, &o, w, NULL, 0, NULL, NULL, &ctl, NULL);
	CHECK(s == ENG_ECANCEL, "cancel flag stops the integration (status %d)", s);
	eng_control late = {.deadline = eng_now() - 1.0};
	s = eng_ode_rkf45(f_harm, NULL, 2, 0.0, 5.0, y, &o, w, NULL, 0, NULL, NULL, &late, NULL);
	CHECK(s == ENG_ETIME, "past deadline stops the integration (status %d)", s);
	o.max_steps = 10;
	y[0] = 1.0;
	y[1] = 0.0;
	s = eng_ode_rkf45(f_harm, NULL, 2, 0.0, 50.0, y, &o, w, NULL, 0, NULL, NULL, NULL, NULL);
	CHECK(s == ENG_EMAXITER, "step cap gives ENG_EMAXITER (status %d)", s);
	eng_ode_work_free(w);

	o = eng_ode_opts_default();
	w = eng_ode_work_alloc(1);
	double yb = 1.0;
	eng_ode_stats st;
	s = eng_ode_rkf45(f_blow, NULL, 1, 0.0, 2.0, &yb, &o, w, NULL, 0, NULL, NULL, NULL, &st);
	CHECK(s == ENG_EMAXITER && st.t_reached < 1.0 && st.t_reached > 0.99,
	      "blow-up of y'=y^2 at t=1 stops with ENG_EMAXITER at t=%.6f", st.t_reached);
	yb = 1.0;
	s = eng_ode_rkf45(f_blow, NULL, 1, 0.0, 0.5, &yb, &o, w, NULL, 0, obs_stop, NULL, NULL,
			  &st);
	CHECK(s == ENG_ERANGE && st.naccept == 3, "an observer's status stops the integration");
	double bad[3] = {0.0, 0.3, 0.2};
	yb = 1.0;
	CHECK(eng_ode_rkf45(f_blow, NULL, 1, 0.0, 0.5, &yb, &o, w, bad, 3, NULL, NULL, NULL,
			    NULL) == ENG_EINVAL,
	      "decreasing output times are rejected");
	CHECK(eng_ode_rkf45(f_blow, NULL, 1, 0.5, 0.5, &yb, &o, w, NULL, 0, NULL, NULL, NULL,
			    NULL) == ENG_EINVAL,
	      "an empty interval is rejected");
	yb = NAN;
	CHECK(eng_ode_rkf45(f_blow, NULL, 1, 0.0, 0.5, &yb, &o, w, NULL, 0, NULL, NULL, NULL,
			    NULL) == ENG_EINVAL,
	      "a NaN initial state is rejected");
	yb = 1.0;
	CHECK(eng_ode_rkf45(f_blow, NULL, 2, 0.0, 0.5, &yb, &o, w, NULL, 0, NULL, NULL, NULL,
			    NULL) == ENG_EINVAL,
	      "a workspace of the wrong size is rejected");
	o.rtol = 0.0;
	o.atol = 0.0;
	CHECK(eng_ode_rkf45(f_blow, NULL, 1, 0.0, 0.5, &yb, &o, w, NULL, 0, NULL, NULL, NULL,
			    NULL) == ENG_EINVAL,
	      "all-zero tolerances are rejected");
	CHECK(eng_ode_work_alloc(0) == NULL, "a workspace for 0 components is refused");
	eng_ode_work_free(w);
}

int main(void)
{
	test_pair_order();
	test_exponential();
	test_harmonic();
	test_output();
	test_stiffish();
	test_control();
	return check_done();
}
