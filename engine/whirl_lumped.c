/* engine/whirl_lumped.c: the lumped bit-holewall contact model of sec. 5.3: eq. 5.31 by
 * RKF45 from rest, steady state by eq. 5.42 (whirl_regime.c), the closed form 5.35-5.40, sweeps. */
#include "whirl.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define LP_RTOL_DEFAULT 1e-6
#define LP_SLIP_DEFAULT 1e-3   /* slip regularisation as a fraction of R_b omega */
#define LP_SETTLE_DEFAULT 0.25 /* last quarter of the run: 5 s of the thesis' 20 s runs */
#define LP_STABLE_H 3.0        /* RKF45 steps at least ~ duration omega2 / 3 (stability) */

/* Parameters with defaults resolved and derived constants. */
typedef struct {
	eng_whirl_lumped_params p;
	double C;      /* viscous damping, N s/m */
	double omega2; /* sqrt((K + Kc)/M) */
} lp_model;

static int pos(double v)
{
	return isfinite(v) && v > 0.0;
}

static int nonneg(double v)
{
	return isfinite(v) && v >= 0.0;
}

int eng_whirl_lumped_check(const eng_whirl_lumped_params *p)
{
	if (!p || !pos(p->mass) || !pos(p->stiffness) || !nonneg(p->damping_ratio) ||
	    !pos(p->contact_stiffness) || !nonneg(p->clearance) || !pos(p->bit_radius) ||
	    !nonneg(p->friction) || !pos(p->rotation_speed) || !nonneg(p->unbalance_force) ||
	    !pos(p->duration) || !nonneg(p->rtol) || !(p->rtol < 0.1) ||
	    !nonneg(p->slip_velocity) || !nonneg(p->settle_fraction) ||
	    !(p->settle_fraction < 1.0) || p->output_points < 0 || p->output_points == 1)
		return ENG_EINVAL;
	if (p->output_points > ENG_WHIRL_MAX_SAMPLES)
		return ENG_ERANGE;
	double omega2 = sqrt((p->stiffness + p->contact_stiffness) / p->mass);
	if (p->duration * fmax(omega2, p->rotation_speed) / LP_STABLE_H >
	    (double)ENG_WHIRL_MAX_STEPS)
		return ENG_ERANGE;
	return ENG_OK;
}

static void lp_resolve(const eng_whirl_lumped_params *in, lp_model *m)
{
	m->p = *in;
	eng_whirl_lumped_params *p = &m->p;
	if (p->rtol == 0.0)
		p->rtol = LP_RTOL_DEFAULT;
	if (p->slip_velocity == 0.0)
		p->slip_velocity = LP_SLIP_DEFAULT * p->bit_radius * p->rotation_speed;
	if (p->settle_fraction == 0.0)
		p->settle_fraction = LP_SETTLE_DEFAULT;
	m->C = 2.0 * p->damping_ratio * sqrt(p->stiffness * p->mass);
	m->omega2 = sqrt((p->stiffness + p->contact_stiffness) / p->mass);
}

/* eq. 5.31 with 5.24-5.30; y = {X, Y, X', Y'} */
static void lp_rhs(const lp_model *m, double t, const double *y, double *d)
{
	const eng_whirl_lumped_params *p = &m->p;
	double X = y[0], Y = y[1], Xd = y[2], Yd = y[3];
	double r = hypot(X, Y);
	double fx = 0.0, fy = 0.0;
	if (r > p->clearance && r > 0.0) {
		/* eq. 5.25: K_e = K_c (1 - dr/r) in contact (gamma = 1), 0 in the deadband */
		double Ke = p->contact_stiffness * (1.0 - p->clearance / r);
		/* eq. 5.28: slip velocity of the gauge at the contact point, r Omega + R_b omega,
		 * with r Omega = (X Y' - Y X')/r (eq. 5.42); its sign regularised by tanh so
		 * that rolling without slip (v = 0, the steady backward whirl) is a smooth
		 * state of the ODE rather than a chattering switch */
		double v = (X * Yd - Y * Xd) / r + p->bit_radius * p->rotation_speed;
		double S = tanh(v / p->slip_velocity);
		fx = -Ke * X + S * p->friction * Ke * Y; /* eq. 5.26, 5.29 */
		fy = -Ke * Y - S * p->friction * Ke * X;
	}
	double wt = p->rotation_speed * t;
	fx += p->unbalance_force * cos(wt); /* eq. 5.30, along the bit's x axis */
	fy += p->unbalance_force * sin(wt);
	d[0] = Xd;
	d[1] = Yd;
	d[2] = (fx - m->C * Xd - p->stiffness * X) / p->mass;
	d[3] = (fy - m->C * Yd - p->stiffness * Y) / p->mass;
}

void eng_whirl_lumped_rhs(const eng_whirl_lumped_params *p, double t, const double y[4],
			  double dydt[4])
{
	lp_model m;
	lp_resolve(p, &m);
	lp_rhs(&m, t, y, dydt);
}

static int lp_ode_fn(void *ctx, double t, const double *y, double *dydt)
{
	lp_rhs(ctx, t, y, dydt);
	return ENG_OK;
}

int eng_whirl_closed_form_solve(const eng_whirl_lumped_params *p, eng_whirl_closed_form *out)
{
	memset(out, 0, sizeof(*out));
	if (!p || !pos(p->mass) || !pos(p->stiffness) || !pos(p->contact_stiffness) ||
	    !nonneg(p->clearance) || !pos(p->bit_radius) || !pos(p->rotation_speed))
		return ENG_EINVAL;
	double M = p->mass, K = p->stiffness, Kc = p->contact_stiffness, dr = p->clearance;
	double w = p->rotation_speed, Rb = p->bit_radius;
	double w1s = K / M, w2s = (K + Kc) / M;
	/* eq. 5.38: Omega = a - sqrt(w2^2 + a^2), a = (w2^2 - w1^2) dr / (2 R_b omega), the
	 * negative root of eq. 5.37b; written as -w2^2 / (a + sqrt(w2^2 + a^2)) to avoid the
	 * cancellation when a >> w2 (low rotation speed). (Eq. 5.37a as printed lacks a minus
	 * sign: 5.35 and 5.36 give Omega = -R_b omega (K + K_c - M Omega^2) / (K_c dr), which
	 * is 5.37b.) */
	double a = (w2s - w1s) * dr / (2.0 * Rb * w);
	double W = -w2s / (a + sqrt(w2s + a * a));
	out->whirl_speed = W;
	/* eq. 5.39 equals eq. 5.36 solved for r, -R_b omega / Omega, on the root of 5.37b
	 * (K + K_c - M Omega^2 = -K_c dr Omega / (R_b omega)); the latter stays defined for
	 * dr = 0 where 5.39 reads 0/0 */
	out->whirl_radius = -Rb * w / W;
	out->omega1 = sqrt(w1s);
	out->omega2 = sqrt(w2s); /* eq. 5.40 */
	out->contact_force = Kc * (out->whirl_radius - dr);
	out->in_contact = out->whirl_radius > dr;
	return ENG_OK;
}

/* ---- the simulation and its steady state ------------------------------------------ */

/* The integrator's observer: stores every stride-th sample, feeds the window. */
typedef struct {
	int stride;           /* analysis samples per stored sample */
	int nstore;           /* stored samples */
	double *time, *x, *y; /* NULL when nothing is stored (sweeps) */
	eng_whirl_window win;
} lp_obs;

static int lp_observe(void *ctx, int k, double t, const double *y)
{
	lp_obs *o = ctx;
	if (o->time && k % o->stride == 0) {
		int j = k / o->stride;
		if (j < o->nstore) {
			o->time[j] = t;
			o->x[j] = y[0];
			o->y[j] = y[1];
		}
	}
	eng_whirl_window_add(&o->win, t, y[0], y[1], y[2], y[3]);
	return ENG_OK;
}

void eng_whirl_lumped_result_free(eng_whirl_lumped_result *r)
{
	if (!r)
		return;
	free(r->simulation.time); /* one block holds time, x and y */
	memset(r, 0, sizeof(*r));
}

/* One simulation; stores its time series when store != 0. */
static int lp_simulate(const eng_whirl_lumped_params *in, int store, const eng_control *ctl,
		       eng_whirl_simulation *sim)
{
	int result;
	lp_model m;
	lp_obs o;
	eng_ode_work *w = NULL;
	double *blk = NULL;
	memset(&o, 0, sizeof(o));
	memset(sim, 0, sizeof(*sim));
	if ((result = eng_whirl_lumped_check(in)) != ENG_OK)
		goto out;
	lp_resolve(in, &m);
	const eng_whirl_lumped_params *p = &m.p;

	/* analysis grid: ENG_WHIRL_SAMPLES_PER_PERIOD samples per period of the fastest
	 * motion, max(omega2, omega): omega2 bounds the backward whirl speed (eq. 5.40) and
	 * the contact oscillation; the stored grid is every stride-th analysis sample */
	double wfast = fmax(m.omega2, p->rotation_speed);
	double need = ceil(p->duration * wfast * ENG_WHIRL_SAMPLES_PER_PERIOD / (2.0 * M_PI));
	int nstore;
	if (p->output_points > 0)
		nstore = p->output_points;
	else
		nstore = need + 1 < ENG_WHIRL_MAX_SAMPLES ? (int)need + 1 : ENG_WHIRL_MAX_SAMPLES;
	double stride_d = ceil(need / (nstore - 1));
	if (stride_d < 1.0)
		stride_d = 1.0;
	if (stride_d * (nstore - 1) + 1 > 2147483647.0) {
		result = ENG_ERANGE;
		goto out;
	}
	o.stride = (int)stride_d;
	o.nstore = nstore;
	int nanalysis = o.stride * (nstore - 1) + 1;
	eng_whirl_window_init(&o.win, p->duration * (1.0 - p->settle_fraction), p->duration,
			      p->clearance);
	if (store) {
		blk = malloc(sizeof(double) * 3 * (size_t)nstore);
		if (!blk) {
			result = ENG_ENOMEM;
			goto out;
		}
		o.time = blk;
		o.x = blk + nstore;
		o.y = blk + 2 * (size_t)nstore;
	}
	if (!(w = eng_ode_work_alloc(4))) {
		result = ENG_ENOMEM;
		goto out;
	}

	/* absolute tolerances (for components near zero; the relative part rtol |y| rules
	 * elsewhere): positions relative to the static deflection under the unbalance force,
	 * the scale of the motion (or the clearance when there is no unbalance); velocities
	 * that times the fastest frequency */
	double L = p->unbalance_force / p->stiffness;
	if (!(L > 0.0))
		L = p->clearance > 0.0 ? p->clearance : p->bit_radius;
	double atol[4] = {p->rtol * L, p->rtol * L, p->rtol * L * wfast, p->rtol * L * wfast};
	eng_ode_opts opts = eng_ode_opts_default();
	opts.rtol = p->rtol;
	opts.atol_v = atol;
	opts.max_steps = ENG_WHIRL_MAX_STEPS;
	double y[4] = {0.0, 0.0, 0.0, 0.0}; /* zero initial conditions (sec. 5.3.3) */
	result = eng_ode_rkf45(lp_ode_fn, &m, 4, 0.0, p->duration, y, &opts, w, NULL, nanalysis,
			       lp_observe, &o, ctl, &sim->ode);
	if (result != ENG_OK)
		goto out;
	/* "no whirl" below 1e-6 of the motion's scale: clearance plus static deflection */
	eng_whirl_window_classify(&o.win, p->rotation_speed,
				  1e-6 * (p->clearance + p->unbalance_force / p->stiffness), sim);
	if (store) {
		sim->nsamples = nstore;
		sim->time = o.time;
		sim->x = o.x;
		sim->y = o.y;
		blk = NULL; /* ownership moved to *sim */
	}
out:
	free(blk);
	eng_ode_work_free(w);
	return result;
}

int eng_whirl_lumped_run(const eng_whirl_lumped_params *p, const eng_control *ctl,
			 eng_whirl_lumped_result *out)
{
	int result;
	eng_whirl_lumped_result r;
	memset(&r, 0, sizeof(r));
	memset(out, 0, sizeof(*out));
	if ((result = eng_whirl_lumped_check(p)) != ENG_OK)
		goto out;
	if ((result = eng_whirl_closed_form_solve(p, &r.closed_form)) != ENG_OK)
		goto out;
	if ((result = lp_simulate(p, 1, ctl, &r.simulation)) != ENG_OK)
		goto out;
	*out = r;
	memset(&r, 0, sizeof(r));
out:
	eng_whirl_lumped_result_free(&r);
	return result;
}

/* ---- sweeps --------------------------------------------------------------------- */

/* Forwards a sweep's progress: point i of n maps fraction f to (i + f)/n. */
typedef struct {
	const eng_control *outer;
	int i, n;
} lp_progress;

static void lp_progress_fn(void *ctx, double f)
{
	const lp_progress *pg = ctx;
	eng_control_progress(pg->outer, (pg->i + f) / pg->n);
}

static void lp_sub_control(const eng_control *ctl, lp_progress *pg, eng_control *sub)
{
	memset(sub, 0, sizeof(*sub));
	if (!ctl)
		return;
	sub->cancel = ctl->cancel;
	sub->deadline = ctl->deadline;
	if (ctl->progress) {
		sub->progress = lp_progress_fn;
		sub->progress_ctx = pg;
	}
}

void eng_whirl_sweep_result_free(eng_whirl_sweep_result *r)
{
	if (!r)
		return;
	free(r->values);
	free(r->regime);
	free(r->steady);
	free(r->contact);
	free(r->whirl_speed);
	free(r->whirl_radius);
	free(r->closed_form_speed);
	free(r->closed_form_radius);
	memset(r, 0, sizeof(*r));
}

static void lp_set(eng_whirl_lumped_params *p, eng_whirl_sweep_param param, double v)
{
	if (param == ENG_WHIRL_SWEEP_FRICTION)
		p->friction = v;
	else
		p->rotation_speed = v;
}

int eng_whirl_lumped_sweep(const eng_whirl_lumped_params *base, eng_whirl_sweep_param param,
			   const double *values, int n, const eng_control *ctl,
			   eng_whirl_sweep_result *out)
{
	int result = ENG_OK;
	eng_whirl_sweep_result r;
	memset(&r, 0, sizeof(r));
	memset(out, 0, sizeof(*out));
	if (!base || !values || n < 1 ||
	    (param != ENG_WHIRL_SWEEP_FRICTION && param != ENG_WHIRL_SWEEP_ROTATION_SPEED)) {
		result = ENG_EINVAL;
		goto out;
	}
	if (n > ENG_WHIRL_MAX_SWEEP) {
		result = ENG_ERANGE;
		goto out;
	}
	for (int i = 0; i < n; i++) {
		eng_whirl_lumped_params p = *base;
		lp_set(&p, param, values[i]);
		if ((result = eng_whirl_lumped_check(&p)) != ENG_OK)
			goto out;
	}
	r.parameter = param;
	r.n = n;
	r.critical_index = -1;
	size_t nd = sizeof(double) * (size_t)n, ni = sizeof(int) * (size_t)n;
	r.values = malloc(nd);
	r.regime = malloc(sizeof(*r.regime) * (size_t)n);
	r.steady = malloc(ni);
	r.contact = malloc(ni);
	r.whirl_speed = malloc(nd);
	r.whirl_radius = malloc(nd);
	r.closed_form_speed = malloc(nd);
	r.closed_form_radius = malloc(nd);
	if (!r.values || !r.regime || !r.steady || !r.contact || !r.whirl_speed ||
	    !r.whirl_radius || !r.closed_form_speed || !r.closed_form_radius) {
		result = ENG_ENOMEM;
		goto out;
	}
	memcpy(r.values, values, sizeof(double) * (size_t)n);
	for (int i = 0; i < n; i++) {
		eng_whirl_lumped_params p = *base;
		lp_set(&p, param, values[i]);
		lp_progress pg = {ctl, i, n};
		eng_control sub;
		lp_sub_control(ctl, &pg, &sub);
		eng_whirl_simulation sim;
		eng_whirl_closed_form cf;
		if ((result = eng_whirl_closed_form_solve(&p, &cf)) != ENG_OK)
			goto out;
		if ((result = lp_simulate(&p, 0, ctl ? &sub : NULL, &sim)) != ENG_OK)
			goto out;
		r.regime[i] = sim.regime;
		r.steady[i] = sim.steady;
		r.contact[i] = sim.contact;
		r.whirl_speed[i] = sim.whirl_speed;
		r.whirl_radius[i] = sim.whirl_radius;
		r.closed_form_speed[i] = cf.whirl_speed;
		r.closed_form_radius[i] = cf.whirl_radius;
		if (param == ENG_WHIRL_SWEEP_FRICTION && r.critical_index < 0 && i > 0 &&
		    r.regime[i - 1] != ENG_WHIRL_BACKWARD && r.regime[i] == ENG_WHIRL_BACKWARD)
			r.critical_index = i;
	}
	*out = r;
	memset(&r, 0, sizeof(r));
out:
	eng_whirl_sweep_result_free(&r);
	return result;
}

static int lp_regime_at(const eng_whirl_lumped_params *base, double mu, const eng_control *ctl,
			eng_whirl_regime *reg)
{
	eng_whirl_lumped_params p = *base;
	eng_whirl_simulation sim;
	p.friction = mu;
	int result = lp_simulate(&p, 0, ctl, &sim);
	*reg = sim.regime;
	return result;
}

int eng_whirl_critical_friction(const eng_whirl_lumped_params *base, double mu_lo, double mu_hi,
				double tol, const eng_control *ctl, double *mu_crit)
{
	int result;
	eng_whirl_regime rlo, rhi;
	if (!base || !mu_crit || !nonneg(mu_lo) || !nonneg(mu_hi) || !(mu_lo < mu_hi) ||
	    !pos(tol)) {
		result = ENG_EINVAL;
		goto out;
	}
	if ((result = lp_regime_at(base, mu_lo, ctl, &rlo)) != ENG_OK ||
	    (result = lp_regime_at(base, mu_hi, ctl, &rhi)) != ENG_OK)
		goto out;
	if (rlo == ENG_WHIRL_BACKWARD || rhi != ENG_WHIRL_BACKWARD) {
		result = ENG_EINVAL;
		goto out;
	}
	/* ENG_WHIRL_MAX_SWEEP caps the bisection steps as it caps a sweep's simulations */
	for (int it = 0; mu_hi - mu_lo > tol && it < ENG_WHIRL_MAX_SWEEP; it++) {
		double mid = 0.5 * (mu_lo + mu_hi);
		eng_whirl_regime rm;
		if ((result = lp_regime_at(base, mid, ctl, &rm)) != ENG_OK)
			goto out;
		if (rm == ENG_WHIRL_BACKWARD)
			mu_hi = mid;
		else
			mu_lo = mid;
	}
	*mu_crit = 0.5 * (mu_lo + mu_hi);
out:
	return result;
}

int eng_whirl_lumped_from_mode(const eng_mode *mode, eng_whirl_lumped_params *p)
{
	if (!mode || !p || mode->npoints < 1 || !mode->at_m || !mode->value ||
	    !pos(mode->modal_mass) || !pos(mode->modal_stiffness))
		return ENG_EINVAL;
	int ib = 0;
	for (int i = 1; i < mode->npoints; i++)
		if (mode->at_m[i] > mode->at_m[ib])
			ib = i;
	double ub = mode->value[ib];
	if (!isfinite(ub) || fabs(ub) < 1e-6)
		return ENG_EINVAL;
	/* the modal coordinate q with u(x) = phi(x) q: at the bit u_b = phi_b q, so the
	 * kinetic and strain energies m q'^2/2, k q^2/2 read (m/phi_b^2) u_b'^2/2 ... */
	p->mass = mode->modal_mass / (ub * ub);
	p->stiffness = mode->modal_stiffness / (ub * ub);
	return ENG_OK;
}
