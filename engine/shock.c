/* engine/shock.c: shock-absorber evaluation and design (sec. 3.2.7, Fig. 3.7-3.9): the bit
 * displacement under a constant bit force (|1 / d_g|) and the bit force under a constant bit
 * displacement (|d_g|) with and without candidate subs, band summaries over an operating
 * range, and a bracketed Brent search for the best stiffness (and damping). */
#include "response.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bar.h"

#define BAND_POINTS 200	 /* default samples of the operating band */
#define PEAK_RTOL   1e-7 /* relative tolerance of a refined peak frequency */
#define GRID_1D	    16	 /* default bracketing grid over log stiffness */
#define GRID_2D	    8	 /* default bracketing grid over log damping */
#define INFEASIBLE  1e3	 /* penalty base of an infeasible design in the outer search */

void eng_shock_result_free(eng_shock_result *r)
{
	if (!r)
		return;
	for (int i = 0; i < r->ncases; i++) {
		free(r->cases[i].bit_displacement);
		free(r->cases[i].bit_force);
	}
	free(r->cases);
	free(r->frequency_hz);
	free(r);
}

static int cand_ok(const eng_shock_candidate *c)
{
	return isfinite(c->stiffness) && c->stiffness > 0 && isfinite(c->damping) && c->damping >= 0 &&
	       isfinite(c->at);
}

int eng_shock_model_alloc(const eng_model *m, eng_field field, const eng_shock_candidate *cand,
			  eng_model *out, eng_component **comps)
{
	*comps = NULL;
	if (!m || (field != ENG_FIELD_AXIAL && field != ENG_FIELD_TORSIONAL) || (cand && !cand_ok(cand)))
		return ENG_EINVAL;
	double L = eng_model_length(m);
	if (cand && cand->at > L)
		return ENG_EINVAL;
	int n = m->ncomponents + (cand ? 1 : 0);
	eng_component *c = calloc((size_t)(n ? n : 1), sizeof *c);
	if (!c)
		return ENG_ENOMEM;
	if (m->ncomponents)
		memcpy(c, m->components, sizeof *c * (size_t)m->ncomponents);
	if (cand) {
		eng_component *s = &c[m->ncomponents];
		s->type = ENG_COMP_SHOCK_SUB;
		snprintf(s->name, sizeof s->name, "%s", cand->name);
		s->at = cand->at < 0 ? L : cand->at; /* at the bit: between the string and the bit node */
		if (field == ENG_FIELD_AXIAL) {
			s->stiffness = cand->stiffness;
			s->damping = cand->damping;
			s->torsional_stiffness = INFINITY;
		} else {
			s->stiffness = INFINITY;
			s->torsional_stiffness = cand->stiffness;
			s->torsional_damping = cand->damping;
		}
	}
	*out = *m;
	out->ncomponents = n;
	out->components = c;
	*comps = c;
	return ENG_OK;
}

/* ---- Brent's methods (minimisation and root), written once for this module -------------- */

typedef double (*fn1)(void *ctx, double x);

/* Brent's minimisation on [a, b] (golden section with parabolic steps) to the tolerance
 * rtol |x| + atol. */
static double brent_min(fn1 f, void *ctx, double a, double b, double rtol, double atol, double *fmin_out)
{
	const double cg = 0.3819660112501051;
	double x = a + cg * (b - a), w = x, v = x;
	double fx = f(ctx, x), fw = fx, fv = fx, d = 0, e = 0;
	for (int it = 0; it < ENG_SHOCK_MAX_BRENT; it++) {
		double mid = 0.5 * (a + b), tol1 = rtol * fabs(x) + atol, tol2 = 2 * tol1;
		if (fabs(x - mid) <= tol2 - 0.5 * (b - a))
			break;
		int golden = 1;
		if (fabs(e) > tol1) {
			double r = (x - w) * (fx - fv), q = (x - v) * (fx - fw),
			       p = (x - v) * q - (x - w) * r;
			q = 2 * (q - r);
			if (q > 0)
				p = -p;
			else
				q = -q;
			double etemp = e;
			e = d;
			if (fabs(p) < fabs(0.5 * q * etemp) && p > q * (a - x) && p < q * (b - x)) {
				d = p / q;
				double u = x + d;
				if (u - a < tol2 || b - u < tol2)
					d = x < mid ? tol1 : -tol1;
				golden = 0;
			}
		}
		if (golden) {
			e = (x < mid ? b : a) - x;
			d = cg * e;
		}
		double u = x + (fabs(d) >= tol1 ? d : (d > 0 ? tol1 : -tol1));
		double fu = f(ctx, u);
		if (fu <= fx) {
			if (u < x)
				b = x;
			else
				a = x;
			v = w;
			fv = fw;
			w = x;
			fw = fx;
			x = u;
			fx = fu;
		} else {
			if (u < x)
				a = u;
			else
				b = u;
			if (fu <= fw || w == x) {
				v = w;
				fv = fw;
				w = u;
				fw = fu;
			} else if (fu <= fv || v == x || v == w) {
				v = u;
				fv = fu;
			}
		}
	}
	*fmin_out = fx;
	return x;
}

/* Brent's root (Dekker-Brent) of f on [a, b] with f(a), f(b) of opposite signs. On return
 * [*lo, *hi] (any order) brackets the root within tol, with f values *flo, *fhi. */
static void brent_root(fn1 f, void *ctx, double a, double b, double fa, double fb, double tol, double *lo,
		       double *flo, double *hi, double *fhi)
{
	double c = a, fc = fa, d = b - a, e = d;
	for (int it = 0; it < ENG_SHOCK_MAX_BRENT; it++) {
		if ((fb > 0) == (fc > 0)) {
			c = a;
			fc = fa;
			d = e = b - a;
		}
		if (fabs(fc) < fabs(fb)) {
			a = b;
			b = c;
			c = a;
			fa = fb;
			fb = fc;
			fc = fa;
		}
		double tol1 = 2 * DBL_EPSILON * fabs(b) + 0.5 * tol, xm = 0.5 * (c - b);
		if (fabs(xm) <= tol1 || fb == 0)
			break;
		if (fabs(e) >= tol1 && fabs(fa) > fabs(fb)) {
			double s = fb / fa, p, q;
			if (a == c) {
				p = 2 * xm * s;
				q = 1 - s;
			} else {
				double qq = fa / fc, r = fb / fc;
				p = s * (2 * xm * qq * (qq - r) - (b - a) * (r - 1));
				q = (qq - 1) * (r - 1) * (s - 1);
			}
			if (p > 0)
				q = -q;
			else
				p = -p;
			if (2 * p < fmin(3 * xm * q - fabs(tol1 * q), fabs(e * q))) {
				e = d;
				d = p / q;
			} else {
				d = xm;
				e = d;
			}
		} else {
			d = xm;
			e = d;
		}
		a = b;
		fa = fb;
		b += fabs(d) > tol1 ? d : (xm > 0 ? tol1 : -tol1);
		fb = f(ctx, b);
	}
	*lo = b;
	*flo = fb;
	*hi = c;
	*fhi = fc;
}

/* ---- Band metrics ---------------------------------------------------------------------- */

typedef struct {
	eng_chain *c;
	int which; /* 0: |x_b| = 1/|d|, 1: |F_b| = |d| */
	int st;
} peak_ctx;

static double bit_d(eng_chain *c, double fhz, int *st)
{
	eng_cplx d;
	int s = eng_chain_restrained(c, 2 * M_PI * fhz, 0, &d, NULL);
	if (s == ENG_ESING)
		s = eng_chain_restrained(c, 2 * M_PI * fhz * (1 + 1e-9), 0, &d, NULL);
	if (s) {
		*st = s;
		return NAN;
	}
	return cabs(d);
}

/* negated, for the minimiser */
static double neg_metric(void *ctx, double fhz)
{
	peak_ctx *p = ctx;
	double a = bit_d(p->c, fhz, &p->st);
	if (p->st)
		return 0;
	return p->which ? -a : -1.0 / a;
}

int eng_shock_band_eval(const eng_model *m, eng_field field, double lo_hz, double hi_hz, int npts,
			const eng_control *ctl, eng_shock_band *out)
{
	int st;
	eng_chain *c = NULL;
	double *x = NULL, *F = NULL;
	if (!m || !out || !isfinite(lo_hz) || !isfinite(hi_hz) || lo_hz < 0 || hi_hz < lo_hz)
		return ENG_EINVAL;
	if (npts <= 0)
		npts = BAND_POINTS;
	if (npts < 3 || hi_hz == lo_hz)
		npts = hi_hz == lo_hz ? 1 : 3;
	memset(out, 0, sizeof *out);
	if ((st = eng_bar_chain_alloc(m, field, NULL, 0, NULL, 0, &c, NULL)))
		goto out;
	if (eng_chain_order(c) != 1) {
		st = ENG_EINVAL; /* the bit must move: a fixed bit has no transfer function */
		goto out;
	}
	x = malloc(sizeof(double) * (size_t)npts);
	F = malloc(sizeof(double) * (size_t)npts);
	if (!x || !F) {
		st = ENG_ENOMEM;
		goto out;
	}
	double sx = 0, sf = 0;
	int ix = 0, iF = 0;
	for (int i = 0; i < npts; i++) {
		double f = npts == 1 ? lo_hz : lo_hz + (hi_hz - lo_hz) * i / (npts - 1);
		if ((st = eng_control_check(ctl)))
			goto out;
		double d = bit_d(c, f, &st);
		if (st)
			goto out;
		x[i] = 1.0 / d;
		F[i] = d;
		/* trapezoid weights on the uniform grid: the RMS over the band */
		double wgt = (i == 0 || i == npts - 1) ? 0.5 : 1.0;
		sx += wgt * x[i] * x[i];
		sf += wgt * F[i] * F[i];
		if (x[i] > x[ix])
			ix = i;
		if (F[i] > F[iF])
			iF = i;
	}
	double norm = npts > 1 ? npts - 1 : 1;
	out->rms_displacement = sqrt(sx / norm);
	out->rms_force = sqrt(sf / norm);
	out->peak_displacement = x[ix];
	out->peak_force = F[iF];
	out->peak_displacement_hz = npts == 1 ? lo_hz : lo_hz + (hi_hz - lo_hz) * ix / (npts - 1);
	out->peak_force_hz = npts == 1 ? lo_hz : lo_hz + (hi_hz - lo_hz) * iF / (npts - 1);
	/* refine each interior maximum between its neighbours (Brent) */
	for (int which = 0; which < 2 && npts > 2; which++) {
		int i = which ? iF : ix;
		if (i == 0 || i == npts - 1)
			continue;
		double h = (hi_hz - lo_hz) / (npts - 1);
		peak_ctx pc = {c, which, 0};
		double fv, fpk = brent_min(neg_metric, &pc, lo_hz + (i - 1) * h, lo_hz + (i + 1) * h,
					   PEAK_RTOL, 1e-12, &fv);
		if ((st = pc.st))
			goto out;
		if (-fv > (which ? out->peak_force : out->peak_displacement)) {
			if (which) {
				out->peak_force = -fv;
				out->peak_force_hz = fpk;
			} else {
				out->peak_displacement = -fv;
				out->peak_displacement_hz = fpk;
			}
		}
	}
out:
	free(x);
	free(F);
	eng_chain_free(c);
	return st;
}

/* First undamped natural frequency (Hz) of model m. */
static int first_frequency(const eng_model *m, eng_field field, const eng_control *ctl, double *hz)
{
	eng_chain *c = NULL;
	int st = eng_bar_chain_alloc(m, field, NULL, 0, NULL, 0, &c, NULL), n = 0, below = 0;
	double w = 0;
	if (!st)
		st = eng_chain_roots(c, 0, 1, 1e-10, ctl, &w, &n, &below);
	*hz = !st && n == 1 ? w / (2 * M_PI) : NAN;
	eng_chain_free(c);
	return st;
}

/* The summary of one candidate against a precomputed base band and first frequency. */
static int summarise(const eng_model *m, eng_field field, const eng_shock_candidate *cand, double lo,
		     double hi, int npts, const eng_shock_band *base, double f1_base, int want_f1,
		     const eng_control *ctl, eng_shock_summary *s)
{
	eng_model mm;
	eng_component *comps = NULL;
	int st = eng_shock_model_alloc(m, field, cand, &mm, &comps);
	if (st)
		return st;
	memset(s, 0, sizeof *s);
	s->without = *base;
	if ((st = eng_shock_band_eval(&mm, field, lo, hi, npts, ctl, &s->with)))
		goto out;
	s->displacement_ratio_peak = s->with.peak_displacement / base->peak_displacement;
	s->displacement_ratio_rms = s->with.rms_displacement / base->rms_displacement;
	s->force_ratio_peak = s->with.peak_force / base->peak_force;
	s->force_ratio_rms = s->with.rms_force / base->rms_force;
	s->first_frequency_without_hz = f1_base;
	s->first_frequency_hz = NAN;
	if (want_f1)
		st = first_frequency(&mm, field, ctl, &s->first_frequency_hz);
out:
	free(comps);
	return st;
}

static int band_of(double rpm_min, double rpm_max, double order, double *lo, double *hi)
{
	if (!isfinite(rpm_min) || !isfinite(rpm_max) || !isfinite(order) || rpm_min < 0 || rpm_max < rpm_min)
		return ENG_EINVAL;
	double o = order > 0 ? order : 1;
	*lo = o * rpm_min / 60;
	*hi = o * rpm_max / 60;
	return ENG_OK;
}

int eng_shock_evaluate(const eng_model *m, const eng_shock_params *p, const eng_control *ctl,
		       eng_shock_result **out)
{
	int st = ENG_OK;
	eng_shock_result *r = NULL;
	eng_chain *c = NULL;
	eng_component *comps = NULL;
	if (!out)
		return ENG_EINVAL;
	*out = NULL;
	if (!m || !p || p->ncandidates < 0 || p->ncandidates > ENG_RSP_MAX_CANDIDATES ||
	    (p->ncandidates && !p->candidates) || p->nfreq < 0 || (p->nfreq && !p->freq_hz))
		return ENG_EINVAL;
	for (int i = 0; i < p->ncandidates; i++)
		if (!cand_ok(&p->candidates[i]))
			return ENG_EINVAL;
	for (int i = 0; i < p->nfreq; i++)
		if (!isfinite(p->freq_hz[i]) || p->freq_hz[i] < 0)
			return ENG_EINVAL;
	int summary = p->rpm_max > 0;
	double lo = 0, hi = 0;
	if (summary && (st = band_of(p->rpm_min, p->rpm_max, p->order, &lo, &hi)))
		return st;
	r = calloc(1, sizeof *r);
	if (!r)
		return ENG_ENOMEM;
	r->ncases = 1 + p->ncandidates;
	r->cases = calloc((size_t)r->ncases, sizeof *r->cases);
	r->nfreq = p->nfreq;
	r->frequency_hz = malloc(sizeof(double) * (size_t)(p->nfreq ? p->nfreq : 1));
	if (!r->cases || !r->frequency_hz) {
		st = ENG_ENOMEM;
		goto out;
	}
	if (p->nfreq)
		memcpy(r->frequency_hz, p->freq_hz, sizeof(double) * (size_t)p->nfreq);
	r->band_lo_hz = lo;
	r->band_hi_hz = hi;
	eng_shock_band base;
	memset(&base, 0, sizeof base);
	double f1_base = NAN;
	if (summary) {
		if ((st = eng_shock_band_eval(m, p->field, lo, hi, p->band_points, ctl, &base)))
			goto out;
		if ((st = first_frequency(m, p->field, ctl, &f1_base)))
			goto out;
	}
	for (int k = 0; k < r->ncases; k++) {
		const eng_shock_candidate *cand = k ? &p->candidates[k - 1] : NULL;
		eng_shock_case *cs = &r->cases[k];
		snprintf(cs->name, sizeof cs->name, "%s", cand ? cand->name : "none");
		if (cand) {
			cs->stiffness = cand->stiffness;
			cs->damping = cand->damping;
			cs->at = cand->at < 0 ? eng_model_length(m) : cand->at;
		} else {
			cs->at = NAN;
		}
		cs->bit_displacement = malloc(sizeof(double) * (size_t)(p->nfreq ? p->nfreq : 1));
		cs->bit_force = malloc(sizeof(double) * (size_t)(p->nfreq ? p->nfreq : 1));
		if (!cs->bit_displacement || !cs->bit_force) {
			st = ENG_ENOMEM;
			goto out;
		}
		eng_model mm;
		if ((st = eng_shock_model_alloc(m, p->field, cand, &mm, &comps)))
			goto out;
		if ((st = eng_bar_chain_alloc(&mm, p->field, NULL, 0, NULL, 0, &c, NULL)))
			goto out;
		if (eng_chain_order(c) != 1) {
			st = ENG_EINVAL;
			goto out;
		}
		/* Fig. 3.8: constant bit force -> |x_b| = |1/d_g|; Fig. 3.9: constant bit
		 * displacement -> |F_b| = |d_g| (eq. 3.8 with the sub in the chain) */
		for (int i = 0; i < p->nfreq; i++) {
			if ((i & 63) == 0 && (st = eng_control_check(ctl)))
				goto out;
			double d = bit_d(c, p->freq_hz[i], &st);
			if (st)
				goto out;
			cs->bit_displacement[i] = 1.0 / d;
			cs->bit_force[i] = d;
		}
		eng_chain_free(c);
		c = NULL;
		free(comps);
		comps = NULL;
		if (summary && (st = summarise(m, p->field, cand, lo, hi, p->band_points, &base, f1_base, 1,
					       ctl, &cs->summary)))
			goto out;
		eng_control_progress(ctl, (double)(k + 1) / r->ncases);
	}
	*out = r;
	r = NULL;
out:
	eng_chain_free(c);
	free(comps);
	eng_shock_result_free(r);
	return st;
}

/* ---- Design ------------------------------------------------------------------------------ */

typedef struct {
	const eng_model *m;
	const eng_shock_design_params *p;
	const eng_control *ctl;
	double lo, hi;
	eng_shock_band base;
	double c; /* damping of the current inner search */
	double u; /* log stiffness of the current outer evaluation */
	int evals, st;
} design_ctx;

/* phi: band-averaged force ratio; g: displacement peak ratio minus the limit (<= 0 feasible) */
static void design_eval(design_ctx *d, double k, double c, double *phi, double *g)
{
	*phi = NAN;
	*g = NAN;
	if (d->st)
		return;
	eng_shock_candidate cand = {"design", k, c, d->p->at};
	eng_shock_summary s;
	d->evals++;
	d->st = summarise(d->m, d->p->field, &cand, d->lo, d->hi, d->p->band_points, &d->base, NAN, 0, d->ctl,
			  &s);
	if (d->st)
		return;
	*phi = s.force_ratio_rms;
	*g = s.displacement_ratio_peak - d->p->max_displacement_ratio;
}

static double f_phi(void *ctx, double u)
{
	design_ctx *d = ctx;
	double phi, g;
	design_eval(d, exp(u), d->c, &phi, &g);
	return d->st ? 0 : phi;
}

static double f_g(void *ctx, double u)
{
	design_ctx *d = ctx;
	double phi, g;
	design_eval(d, exp(u), d->c, &phi, &g);
	return d->st ? 0 : g;
}

/* The 1-D constrained search over log stiffness at damping d->c: *u, *phi, *g of the best
 * feasible point (or, none feasible, of the least infeasible one); returns feasibility. */
static int inner_search(design_ctx *d, int n, double rtol, double *ubest, double *phibest, double *gbest)
{
	double u0 = log(d->p->k_min), u1 = log(d->p->k_max);
	double uu[64], ph[64], gg[64];
	int feasible = 0;
	double bu = NAN, bp = INFINITY, bg = INFINITY;
	for (int i = 0; i < n; i++) {
		uu[i] = u0 + (u1 - u0) * i / (n - 1);
		design_eval(d, exp(uu[i]), d->c, &ph[i], &gg[i]);
		if (d->st)
			return 0;
	}
	/* candidates: feasible local minima of phi (refined by Brent between the neighbours) */
	for (int i = 0; i < n; i++) {
		if (gg[i] > 0)
			continue;
		if ((i > 0 && ph[i] > ph[i - 1]) || (i < n - 1 && ph[i] > ph[i + 1]))
			continue;
		double cu = uu[i], cp = ph[i], cgv = gg[i];
		double a = uu[i > 0 ? i - 1 : 0], b = uu[i < n - 1 ? i + 1 : n - 1];
		double fm, um = brent_min(f_phi, d, a, b, 0, rtol, &fm); /* log k: absolute = relative in k */
		if (d->st)
			return 0;
		if (fm < cp) {
			double p2, g2;
			design_eval(d, exp(um), d->c, &p2, &g2);
			if (d->st)
				return 0;
			if (g2 <= 0) {
				cu = um;
				cp = p2;
				cgv = g2;
			}
		}
		if (cp < bp) {
			bu = cu;
			bp = cp;
			bg = cgv;
			feasible = 1;
		}
	}
	/* candidates: crossings of the displacement limit (Brent root, feasible side kept) */
	for (int i = 0; i + 1 < n; i++) {
		if ((gg[i] <= 0) == (gg[i + 1] <= 0))
			continue;
		double lo, flo, hi, fhi;
		brent_root(f_g, d, uu[i], uu[i + 1], gg[i], gg[i + 1], rtol, &lo, &flo, &hi, &fhi);
		if (d->st)
			return 0;
		double ub = flo <= 0 ? lo : hi, p2, g2;
		design_eval(d, exp(ub), d->c, &p2, &g2);
		if (d->st)
			return 0;
		if (g2 <= 0 && p2 < bp) {
			bu = ub;
			bp = p2;
			bg = g2;
			feasible = 1;
		}
	}
	if (!feasible) {
		for (int i = 0; i < n; i++)
			if (gg[i] < bg) {
				bu = uu[i];
				bp = ph[i];
				bg = gg[i];
			}
	}
	*ubest = bu;
	*phibest = bp;
	*gbest = bg;
	return feasible;
}

typedef struct {
	design_ctx *d;
	int n;
	double rtol;
	double best_psi, best_u, best_v, best_g;
	int best_feasible;
} outer_ctx;

/* psi(v): the inner optimum at damping e^v, penalised when infeasible */
static double f_psi(void *ctx, double v)
{
	outer_ctx *o = ctx;
	double u, phi, g;
	o->d->c = exp(v);
	int fe = inner_search(o->d, o->n, o->rtol, &u, &phi, &g);
	if (o->d->st)
		return 0;
	double psi = fe ? phi : INFEASIBLE + g;
	if (psi < o->best_psi) {
		o->best_psi = psi;
		o->best_u = u;
		o->best_v = v;
		o->best_g = g;
		o->best_feasible = fe;
	}
	return psi;
}

int eng_shock_design(const eng_model *m, const eng_shock_design_params *p, const eng_control *ctl,
		     eng_shock_design_result *out)
{
	int st;
	if (!m || !p || !out)
		return ENG_EINVAL;
	memset(out, 0, sizeof *out);
	if (!isfinite(p->k_min) || !isfinite(p->k_max) || p->k_min <= 0 || p->k_max <= p->k_min ||
	    !isfinite(p->c_min) || !isfinite(p->c_max) || p->c_min < 0 || p->c_max < p->c_min ||
	    (p->c_max > p->c_min && p->c_min <= 0) || !isfinite(p->max_displacement_ratio) ||
	    p->max_displacement_ratio <= 0 || !isfinite(p->at) || p->grid > 64 || p->grid == 1 ||
	    p->grid == 2)
		return ENG_EINVAL;
	design_ctx d;
	memset(&d, 0, sizeof d);
	d.m = m;
	d.p = p;
	d.ctl = ctl;
	d.c = p->c_min;
	if ((st = band_of(p->rpm_min, p->rpm_max, p->order, &d.lo, &d.hi)))
		return st;
	if (p->rpm_max <= 0)
		return ENG_EINVAL;
	if ((st = eng_shock_band_eval(m, p->field, d.lo, d.hi, p->band_points, ctl, &d.base)))
		return st;
	double rtol = p->rtol > 0 ? p->rtol : 1e-3;
	int two_d = p->c_max > p->c_min;
	outer_ctx o = {&d,  p->grid > 0 ? p->grid : GRID_1D, rtol, INFINITY,
		       NAN, log(fmax(p->c_min, 1e-300)),     NAN,  0};
	if (!two_d) {
		double u, phi, g;
		o.best_feasible = inner_search(&d, o.n, rtol, &u, &phi, &g);
		o.best_u = u;
		o.best_g = g;
	} else {
		int nc = p->grid > 0 ? p->grid / 2 + 1 : GRID_2D;
		double v0 = log(p->c_min), v1 = log(p->c_max), vv[64], ps[64];
		int ib = 0;
		for (int j = 0; j < nc; j++) {
			vv[j] = v0 + (v1 - v0) * j / (nc - 1);
			ps[j] = f_psi(&o, vv[j]);
			if (d.st)
				break;
			if (ps[j] < ps[ib])
				ib = j;
			eng_control_progress(ctl, 0.7 * (j + 1) / nc);
		}
		if (!d.st) {
			double fv;
			brent_min(f_psi, &o, vv[ib > 0 ? ib - 1 : 0], vv[ib < nc - 1 ? ib + 1 : nc - 1], 0,
				  rtol, &fv);
		}
	}
	if ((st = d.st))
		return st;
	out->feasible = o.best_feasible;
	out->stiffness = exp(o.best_u);
	out->damping = two_d ? exp(o.best_v) : p->c_min;
	eng_shock_candidate best = {"design", out->stiffness, out->damping, p->at};
	double f1 = NAN;
	if ((st = first_frequency(m, p->field, ctl, &f1)))
		return st;
	st = summarise(m, p->field, &best, d.lo, d.hi, p->band_points, &d.base, f1, 1, ctl, &out->summary);
	out->evaluations = d.evals + 1;
	eng_control_progress(ctl, 1);
	return st;
}
