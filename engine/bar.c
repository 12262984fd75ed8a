/* engine/bar.c: axial and torsional elements, the chain builder and the modal analysis of
 * chapter 3 (eq. 3.1-3.3, 3.12-3.14, Appendix A).
 *
 * Bar element (eq. 3.3, in the sign convention of the finite element method: end forces
 * positive along the axis): with the wave number k^2 = (mu w^2 - i w c) / S, where S = EA
 * (GJ), mu = rho A (rho J) and c the distributed viscous damping (DESIGN 3.1), and z = kL,
 *   D = (S / L) [ z cot z   -z csc z ]
 *               [ -z csc z   z cot z ].
 * z cot z and z csc z are even in z, so the root with Im z >= 0 is used and both are
 * evaluated through e^{2iz}, which stays bounded: no overflow for long damped sections. */
#include "bar.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define SERIES_Z 1e-3   /* below |z| the Taylor series of z cot z, z csc z is exact to 1e-18 */

typedef struct {
	double L;  /* m */
	double S;  /* EA (N) or GJ (N m2) */
	double mu; /* rho A (kg/m) or rho J (kg m) */
	eng_damping_model damp;
	double c;     /* viscous: distributed damping already scaled to the field */
	double scale; /* torsional: J/A applied to the axial damping coefficient; axial: 1 */
	double ro, ri, nu, rho_f, eta, k_gamma; /* Squire-Whitehouse, eq. 3.4-3.5 */
} bar_elem;

typedef struct {
	double m, k, c;
} lumped;

typedef struct {
	double k, c;
} spring;

/* eq. 3.4 + 3.5: distributed damping coefficient (N s/m2) at omega */
static double sw_damping(double ro, double ri, double nu, double rho_f, double eta, double k_gamma,
			 double omega)
{
	double w = fabs(omega);
	double gr = M_PI * M_PI * nu * nu * ro * ro * rho_f * w * k_gamma;
	double gv = M_PI * (ri + ro) * sqrt(2 * w * rho_f * eta);
	return gr + gv;
}

static double elem_damping(const bar_elem *e, double omega)
{
	switch (e->damp) {
	case ENG_DAMP_VISCOUS:
		return e->c;
	case ENG_DAMP_SQUIRE_WHITEHOUSE:
		return e->scale * sw_damping(e->ro, e->ri, e->nu, e->rho_f, e->eta, e->k_gamma, omega);
	default:
		return 0;
	}
}

double eng_bar_damping(const eng_model *m, const eng_section *s, double omega)
{
	switch (m->damping.model) {
	case ENG_DAMP_VISCOUS:
		return m->damping.coefficient;
	case ENG_DAMP_SQUIRE_WHITEHOUSE:
		return sw_damping(s->outer_diameter / 2, s->inner_diameter / 2, s->material.poisson_ratio,
				  m->mud.density, m->mud.viscosity, m->damping.k_gamma, omega);
	default:
		return 0;
	}
}

/* z cot z and z csc z for real z (undamped). */
static void g_real(double z, double *g1, double *g2)
{
	if (fabs(z) < SERIES_Z) {
		double z2 = z * z;
		*g1 = 1 - z2 / 3 - z2 * z2 / 45;
		*g2 = 1 + z2 / 6 + 7 * z2 * z2 / 360;
		return;
	}
	double s, c;
	sincos(z, &s, &c);
	*g1 = z * c / s;
	*g2 = z / s;
}

/* z cot z and z csc z for complex z, bounded evaluation through e^{2iz} with Im z >= 0. */
static void g_cplx(eng_cplx z, eng_cplx *g1, eng_cplx *g2)
{
	if (cimag(z) < 0)
		z = -z;
	if (creal(z) * creal(z) + cimag(z) * cimag(z) < SERIES_Z * SERIES_Z) {
		eng_cplx z2 = z * z;
		*g1 = 1 - z2 / 3 - z2 * z2 / 45;
		*g2 = 1 + z2 / 6 + 7 * z2 * z2 / 360;
		return;
	}
	eng_cplx e1 = cexp(I * z); /* |e1| <= 1 */
	eng_cplx e2 = e1 * e1;
	/* cot z = i (e2 + 1) / (e2 - 1), csc z = 2 i e1 / (e2 - 1) */
	*g1 = z * I * (e2 + 1) / (e2 - 1);
	*g2 = z * 2 * I * e1 / (e2 - 1);
}

static int bar_dsm(const void *data, double omega, unsigned flags, eng_cplx *D, eng_cplx *dD, int *j0)
{
	const bar_elem *e = data;
	double c = (flags & ENG_UNDAMPED) ? 0 : elem_damping(e, omega);
	double f = e->S / e->L;
	eng_cplx g1, g2;
	if (c == 0) {
		double z = omega * e->L * sqrt(e->mu / e->S), r1, r2;
		g_real(z, &r1, &r2);
		if (!isfinite(r1) || !isfinite(r2))
			return ENG_ESING; /* exactly on a clamped-clamped frequency: sin z = 0 */
		g1 = r1;
		g2 = r2;
		if (j0)
			*j0 = (int)floor(fabs(z) / M_PI);
		if (dD) {
			double d1, d2, dz = e->L * sqrt(e->mu / e->S);
			if (fabs(z) < SERIES_Z) {
				d1 = -2 * z / 3 - 4 * z * z * z / 45;
				d2 = z / 3 + 7 * z * z * z / 90;
			} else {
				d1 = (r1 - r2 * r2) / z;
				d2 = r2 * (1 - r1) / z;
			}
			dD[0] = dD[3] = f * dz * d1;
			dD[1] = dD[2] = -f * dz * d2;
		}
	} else {
		if (dD)
			return ENG_EUNSUPPORTED;
		eng_cplx k2 = (e->mu * omega * omega - I * omega * c) / e->S;
		g_cplx(e->L * csqrt(k2), &g1, &g2);
		if (j0)
			*j0 = 0;
	}
	D[0] = D[3] = f * g1;
	D[1] = D[2] = -f * g2;
	return ENG_OK;
}

/* u(s) = [u1 sin k(L-s) + u2 sin ks] / sin kL, the exact shape inside the element. */
static int bar_shape(const void *data, double omega, unsigned flags, double s, const eng_cplx *u,
		     eng_cplx *out)
{
	const bar_elem *e = data;
	double c = (flags & ENG_UNDAMPED) ? 0 : elem_damping(e, omega);
	eng_cplx k = csqrt((e->mu * omega * omega - I * omega * c) / e->S);
	if (cimag(k) < 0)
		k = -k;
	eng_cplx z = k * e->L;
	eng_cplx rl, rr; /* ratios sin k(L-s)/sin kL and sin ks/sin kL */
	if (creal(z) * creal(z) + cimag(z) * cimag(z) < SERIES_Z * SERIES_Z) {
		rr = s / e->L;
		rl = 1 - rr;
	} else if (c == 0) {
		double kr = creal(k);
		double den = sin(kr * e->L);
		if (den == 0)
			return ENG_ESING;
		rr = sin(kr * s) / den;
		rl = sin(kr * (e->L - s)) / den;
	} else {
		/* sin(k a)/sin(k L) = (e^{ik(L-a)} - e^{ik(L+a)}) / (1 - e^{2ikL}), all bounded */
		eng_cplx den = 1 - cexp(2 * I * z);
		rr = (cexp(I * k * (e->L - s)) - cexp(I * k * (e->L + s))) / den;
		double a = e->L - s;
		rl = (cexp(I * k * (e->L - a)) - cexp(I * k * (e->L + a))) / den;
	}
	out[0] = rl * u[0] + rr * u[1];
	return ENG_OK;
}

/* eng_element_split_fn: the pieces [0, tL] and [tL, L] of a uniform bar */
static int bar_split(const void *data, double t, void *left, void *right)
{
	bar_elem *l = left, *r = right;
	*l = *r = *(const bar_elem *)data;
	l->L *= t;
	r->L -= l->L;
	return l->L > 0 && r->L > 0 ? ENG_OK : ENG_EINVAL;
}

static int lumped_fn(const void *data, double omega, unsigned flags, eng_cplx *K, eng_cplx *dK)
{
	const lumped *l = data;
	double c = (flags & ENG_UNDAMPED) ? 0 : l->c;
	K[0] = l->k + I * omega * c - omega * omega * l->m;
	if (dK)
		dK[0] = -2 * omega * l->m;
	return ENG_OK;
}

/* eq. 3.1 / 3.12 as a two-node element: D = (K + i w C) [1 -1; -1 1] */
static int spring_dsm(const void *data, double omega, unsigned flags, eng_cplx *D, eng_cplx *dD, int *j0)
{
	const spring *s = data;
	eng_cplx k = s->k + ((flags & ENG_UNDAMPED) ? 0 : I * omega * s->c);
	D[0] = D[3] = k;
	D[1] = D[2] = -k;
	if (dD)
		dD[0] = dD[1] = dD[2] = dD[3] = 0;
	if (j0)
		*j0 = 0;
	return ENG_OK;
}

/* Is component c a series spring in this field? */
static int is_series_spring(const eng_component *c, eng_field field)
{
	if (c->type != ENG_COMP_SHOCK_SUB)
		return 0;
	return field == ENG_FIELD_AXIAL ? isfinite(c->stiffness) : isfinite(c->torsional_stiffness);
}

static int add_end(eng_chain *ch, int node, const eng_end1 *end, double extra_mass)
{
	if (end->fixed)
		return eng_chain_fix(ch, node, 1u);
	lumped l = {end->mass + extra_mass, end->stiffness, end->damping};
	if (l.m == 0 && l.k == 0 && l.c == 0)
		return ENG_OK;
	return eng_chain_add_nodal(ch, node, lumped_fn, &l, sizeof l);
}

/* The bar element of the section spanning [x0, x1] between node and node + 1 (eq. 3.3;
 * damping eq. 3.1, 3.4-3.5). ENG_EINVAL when the Squire-Whitehouse damping has no mud. */
static int add_section(eng_chain *ch, const eng_model *m, eng_field field, int node, double x0, double x1)
{
	int st = ENG_OK;
	int si = eng_model_section_at(m, 0.5 * (x0 + x1));
	const eng_section *sec = &m->sections[si < 0 ? m->nsections - 1 : si];
	double ro = sec->outer_diameter / 2, ri = sec->inner_diameter / 2;
	double A = M_PI * (ro * ro - ri * ri);
	double J = M_PI / 2 * (ro * ro * ro * ro - ri * ri * ri * ri);
	double scale = field == ENG_FIELD_AXIAL ? 1.0 : J / A;
	bar_elem e = {
	    .L = x1 - x0,
	    .S = field == ENG_FIELD_AXIAL ? sec->material.youngs_modulus * A : sec->material.shear_modulus * J,
	    .mu = sec->material.density * (field == ENG_FIELD_AXIAL ? A : J),
	    .damp = m->damping.model,
	    .c = m->damping.model == ENG_DAMP_VISCOUS ? m->damping.coefficient * scale : 0,
	    .scale = scale,
	    .ro = ro,
	    .ri = ri,
	    .nu = sec->material.poisson_ratio,
	    .rho_f = m->mud.density,
	    .eta = m->mud.viscosity,
	    .k_gamma = m->damping.k_gamma,
	};
	if (e.damp == ENG_DAMP_SQUIRE_WHITEHOUSE && !m->mud.present) {
		st = ENG_EINVAL; /* eq. 3.4-3.5 need the mud's density and viscosity */
		goto out;
	}
	if ((st = eng_chain_set_element(ch, node, bar_dsm, bar_shape, &e, sizeof e)))
		goto out;
	st = eng_chain_set_element_split(ch, node, bar_split);
out:
	return st;
}

int eng_bar_chain_alloc(const eng_model *m, eng_field field, const double *master_at, int nmasters,
			const double *extra_at, int nextra, eng_chain **out, int *master_node)
{
	int st = ENG_OK;
	double *pos = NULL;
	int *upper = NULL, *lower = NULL;
	eng_chain *ch = NULL;
	*out = NULL;
	if (field != ENG_FIELD_AXIAL && field != ENG_FIELD_TORSIONAL)
		return ENG_EINVAL;
	if ((st = eng_model_check(m)))
		return st;
	if (nmasters < 0 || nextra < 0 || (nmasters && !master_at) || (nextra && !extra_at))
		return ENG_EINVAL;
	const double L = eng_model_length(m);
	const double tol = 1e-9 * fmax(1.0, L);
	int nu = 0;
	if ((st = eng_model_positions(m, master_at, nmasters, extra_at, nextra, &pos, &nu)))
		goto out;
	/* nodes: one per position plus one per series spring at it */
	upper = malloc(sizeof(int) * (size_t)nu);
	lower = malloc(sizeof(int) * (size_t)nu);
	if (!upper || !lower) {
		st = ENG_ENOMEM;
		goto out;
	}
	int nn = 0;
	for (int i = 0; i < nu; i++) {
		upper[i] = nn++;
		for (int k = 0; k < m->ncomponents; k++)
			if (is_series_spring(&m->components[k], field) && fabs(m->components[k].at - pos[i]) <= tol)
				nn++;
		lower[i] = nn - 1;
	}
	ch = eng_chain_alloc(1, nn);
	if (!ch) {
		st = ENG_ENOMEM;
		goto out;
	}
	for (int i = 0; i < nu; i++) {
		int node = upper[i];
		if ((st = eng_chain_set_position(ch, node, pos[i])))
			goto out;
		for (int k = 0; k < m->ncomponents; k++) {
			const eng_component *c = &m->components[k];
			if (!is_series_spring(c, field) || fabs(c->at - pos[i]) > tol)
				continue;
			spring sp = field == ENG_FIELD_AXIAL ? (spring){c->stiffness, c->damping}
							     : (spring){c->torsional_stiffness, c->torsional_damping};
			if ((st = eng_chain_set_element(ch, node, spring_dsm, NULL, &sp, sizeof sp)))
				goto out;
			node++;
			if ((st = eng_chain_set_position(ch, node, pos[i])))
				goto out;
		}
		if (i + 1 == nu)
			break;
		if ((st = add_section(ch, m, field, lower[i], pos[i], pos[i + 1])))
			goto out;
	}
	/* lumped masses (inertias) at the upper node of their position */
	for (int k = 0; k < m->ncomponents; k++) {
		const eng_component *c = &m->components[k];
		if (c->type != ENG_COMP_MASS)
			continue;
		double mm = field == ENG_FIELD_AXIAL ? c->mass : c->inertia;
		if (mm == 0)
			continue;
		int i = 0;
		while (i + 1 < nu && fabs(pos[i] - c->at) > tol)
			i++;
		lumped l = {mm, 0, 0};
		if ((st = eng_chain_add_nodal(ch, upper[i], lumped_fn, &l, sizeof l)))
			goto out;
	}
	const eng_end1 *top = field == ENG_FIELD_AXIAL ? &m->top.axial : &m->top.torsional;
	const eng_end1 *bit = field == ENG_FIELD_AXIAL ? &m->bit.axial : &m->bit.torsional;
	if ((st = add_end(ch, 0, top, 0)))
		goto out;
	if ((st = add_end(ch, nn - 1, bit, field == ENG_FIELD_AXIAL ? m->bit.mass : m->bit.inertia)))
		goto out;
	if ((st = eng_chain_set_master(ch, nn - 1)))
		goto out;
	for (int k = 0; k < nmasters; k++) {
		double x = fmin(fmax(master_at[k], 0), L);
		int i = 0;
		while (i + 1 < nu && fabs(pos[i] - x) > tol)
			i++;
		if ((st = eng_chain_set_master(ch, upper[i])))
			goto out;
		if (master_node)
			master_node[k] = upper[i];
	}
	*out = ch;
	ch = NULL;
out:
	eng_chain_free(ch);
	free(pos);
	free(upper);
	free(lower);
	return st;
}

typedef struct {
	const eng_model *m;
	eng_field field;
} bar_build_ctx;

static int bar_build(void *ctx, const double *extra, int nextra, eng_chain **out)
{
	const bar_build_ctx *b = ctx;
	return eng_bar_chain_alloc(b->m, b->field, NULL, 0, extra, nextra, out, NULL);
}

/* One mode: shape recovery, with sections split where an element sits on its own pole. */
static int bar_mode(const eng_model *m, eng_field field, double omega, int npts, eng_mode *mode)
{
	int st;
	double extra[ENG_BAR_MAX_POLE_SPLITS];
	eng_chain *ch = NULL;
	eng_cplx *u = NULL;
	double mass = 0;
	bar_build_ctx bc = {m, field};
	st = eng_chain_mode_rebuild(bar_build, &bc, extra, 0, ENG_BAR_MAX_POLE_SPLITS, omega, 0, &ch, &u, &mass);
	if (st)
		goto out;
	double L = eng_model_length(m);
	mode->npoints = npts;
	mode->at_m = malloc(sizeof(double) * (size_t)npts);
	mode->value = malloc(sizeof(double) * (size_t)npts);
	if (!mode->at_m || !mode->value) {
		st = ENG_ENOMEM;
		goto out;
	}
	/* normalised by the peak of the exact shape, wherever it lies between the points */
	double xp;
	eng_cplx peak;
	if ((st = eng_chain_shape_peak(ch, omega, ENG_UNDAMPED, u, 0, &xp, &peak)))
		goto out;
	double amax = creal(peak);
	if (!(fabs(amax) > 0)) {
		st = ENG_ESING;
		goto out;
	}
	for (int i = 0; i < npts; i++) {
		double x = L * (double)i / (double)(npts - 1);
		eng_cplx v;
		if ((st = eng_chain_shape_at(ch, omega, ENG_UNDAMPED, u, x, 0, &v)))
			goto out;
		mode->at_m[i] = x;
		mode->value[i] = creal(v) / amax;
	}
	mode->frequency_hz = omega / (2 * M_PI);
	mode->modal_mass = mass / (amax * amax);
	mode->modal_stiffness = omega * omega * mode->modal_mass;
out:
	eng_chain_free(ch);
	free(u);
	return st;
}

int eng_modal_bar(const eng_model *m, eng_field field, const eng_modal_params *p, const eng_control *ctl,
		  eng_modal_result **out)
{
	int st = ENG_OK;
	eng_chain *ch = NULL;
	double *roots = NULL;
	eng_modal_result *r = NULL;
	*out = NULL;
	if (!p || p->modes < 1 || p->shape_points < 2 || !isfinite(p->max_frequency))
		return ENG_EINVAL;
	if ((st = eng_bar_chain_alloc(m, field, NULL, 0, NULL, 0, &ch, NULL)))
		goto out;
	roots = malloc(sizeof(double) * (size_t)p->modes);
	r = calloc(1, sizeof *r);
	if (!roots || !r) {
		st = ENG_ENOMEM;
		goto out;
	}
	int n = 0, below = 0;
	double wmax = p->max_frequency > 0 ? 2 * M_PI * p->max_frequency : 0;
	if ((st = eng_chain_roots(ch, wmax, p->modes, p->rtol, ctl, roots, &n, &below)))
		goto out;
	r->modes = calloc((size_t)(n ? n : 1), sizeof *r->modes);
	if (!r->modes) {
		st = ENG_ENOMEM;
		goto out;
	}
	r->max_frequency_hz = p->max_frequency > 0 ? p->max_frequency : (n ? roots[n - 1] / (2 * M_PI) : 0);
	r->count_below_max = p->max_frequency > 0 ? below : n;
	r->truncated = p->max_frequency > 0 && below > p->modes;
	for (int k = 0; k < n; k++) {
		if ((st = eng_control_check(ctl)))
			goto out;
		r->modes[k].index = k + 1;
		st = bar_mode(m, field, roots[k], p->shape_points, &r->modes[k]);
		r->nmodes = k + 1;
		if (st)
			goto out;
	}
	*out = r;
	r = NULL;
out:
	eng_modal_result_free(r);
	eng_chain_free(ch);
	free(roots);
	return st;
}
