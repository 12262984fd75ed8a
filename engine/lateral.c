/* engine/lateral.c: the lateral chain of a BHA (sec. 4.2.4-4.2.6, Fig. 4.7, eq. 4.10-4.12),
 * the reduction to the bit (eq. 4.14-4.15) and the lateral modal analysis (sec. 4.2.7). */
#include "lateral.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define LAT_BUCKLED_OMEGA   1e-6 /* rad/s: a negative count this low means a buckled string */

double eng_lateral_radius(const eng_model *m)
{
	if (!m->curvature.present)
		return INFINITY;
	if (m->curvature.radius > 0)
		return m->curvature.radius;
	double xi = m->curvature.ratio;
	if (!(xi > 0))
		return INFINITY;
	double phi = 4.0 * atan(2.0 * xi); /* sagitta/chord = tan(phi/4)/2 (eq. 4.17) */
	return eng_model_length(m) / phi;
}

/* Buoyed weight of the string between x and the bit (N). */
static double weight_below(const eng_model *m, double g, double x)
{
	double top = 0, w = 0;
	for (int i = 0; i < m->nsections; i++) {
		const eng_section *sec = &m->sections[i];
		double a = top, b = top + sec->length;
		top = b;
		if (b <= x)
			continue;
		eng_beam_section p;
		eng_beam_section_props(m, sec, g, &p);
		w += p.weight * (b - fmax(a, x));
	}
	return w;
}

static int add_node_term(eng_chain *ch, int node, const eng_lateral_node *n)
{
	return eng_chain_add_nodal(ch, node, eng_lateral_node_fn, n, sizeof *n);
}

static int apply_end(eng_chain *ch, int node, const eng_end_lateral *e, const eng_lateral_opts *o)
{
	switch (e->kind) {
	case ENG_LAT_FREE:
		return ENG_OK;
	case ENG_LAT_CLAMPED:
		return eng_chain_fix(ch, node, 3u);
	case ENG_LAT_PINNED:
		return eng_chain_fix(ch, node, 1u);
	case ENG_LAT_GUIDED:
		return eng_chain_fix(ch, node, 2u);
	case ENG_LAT_SPRING: {
		if (!(e->lateral_stiffness >= 0) || !(e->rotational_stiffness >= 0) ||
		    !isfinite(e->lateral_stiffness) || !isfinite(e->rotational_stiffness))
			return ENG_EINVAL;
		eng_lateral_node n = {.k = e->lateral_stiffness,
				      .kr = e->rotational_stiffness,
				      .whirl = o->whirl,
				      .param = o->param};
		return add_node_term(ch, node, &n);
	}
	}
	return ENG_EINVAL;
}

static int find_node(const double *pos, int n, double x, double tol)
{
	int best = 0;
	for (int i = 0; i < n; i++)
		if (fabs(pos[i] - x) < fabs(pos[best] - x))
			best = i;
	return fabs(pos[best] - x) <= tol ? best : -1;
}

/* The stabilisers (a lateral spring and damper, or a pin for an infinite stiffness) and the
 * lumped masses of the model at their nodes of fine[0..nf). ENG_EINVAL for a component off
 * every node or with a negative or non-finite spring. */
static int add_components(eng_chain *ch, const eng_model *m, const eng_lateral_opts *o, const double *fine,
			  int nf, double tol)
{
	int st = ENG_OK;
	for (int k = 0; k < m->ncomponents; k++) {
		const eng_component *c = &m->components[k];
		int node = find_node(fine, nf, c->at, tol);
		if (node < 0) {
			st = ENG_EINVAL;
			goto out;
		}
		if (c->type == ENG_COMP_STABILIZER) {
			if (isinf(c->stiffness)) {
				st = eng_chain_fix(ch, node, 1u);
			} else {
				if (!(c->stiffness >= 0) || !(c->damping >= 0) || !isfinite(c->damping)) {
					st = ENG_EINVAL;
					goto out;
				}
				eng_lateral_node n = {
				    .k = c->stiffness, .c = c->damping, .whirl = o->whirl, .param = o->param};
				st = add_node_term(ch, node, &n);
			}
		} else if (c->type == ENG_COMP_MASS && c->mass > 0) {
			eng_lateral_node n = {.mass = c->mass, .whirl = o->whirl, .param = o->param};
			st = add_node_term(ch, node, &n);
		}
		if (st)
			goto out;
	}
out:
	return st;
}

int eng_lateral_chain_alloc(const eng_model *m, const eng_lateral_opts *o, const double *master_at,
			    int nmasters, const double *extra_at, int nextra, eng_chain **out,
			    int *master_node)
{
	int st = ENG_OK;
	double *pos = NULL, *fine = NULL;
	eng_chain *ch = NULL;
	*out = NULL;
	if (!o || (st = eng_model_check(m)))
		return st ? st : ENG_EINVAL;
	if (nmasters < 0 || nextra < 0 || (nmasters && !master_at) || (nextra && !extra_at) ||
	    !isfinite(o->spin) || !isfinite(o->wob))
		return ENG_EINVAL;
	const double L = eng_model_length(m), tol = 1e-9 * fmax(1.0, L);
	const double g = o->g > 0 ? o->g : ENG_STANDARD_GRAVITY;
	const double ltol = o->load_tol > 0 ? o->load_tol : 0.005;
	const int distributed = o->axial_load == ENG_LOAD_DISTRIBUTED;
	double R = o->use_curvature ? eng_lateral_radius(m) : INFINITY;
	double kap = isfinite(R) ? 1.0 / R : 0.0;
	int nu = 0;
	if ((st = eng_model_positions(m, master_at, nmasters, extra_at, nextra, &pos, &nu)))
		goto out;
	/* Distributed load: sub-elements so that P changes by at most ltol * scale over each,
	 * with scale the largest |P| along the string (frequency chains) or the string's weight
	 * (buckling chains, where the WOB is the unknown); P at the sub-element midpoint. */
	double wtot = weight_below(m, g, 0.0);
	double pscale = o->param == ENG_BEAM_LOAD ? wtot : fmax(fabs(o->wob), fabs(o->wob - wtot));
	int nf = 0, capf = nu;
	if (distributed && pscale > 0) {
		capf = 1;
		for (int i = 0; i + 1 < nu; i++) {
			double dw = weight_below(m, g, pos[i]) - weight_below(m, g, pos[i + 1]);
			int nsub = (int)ceil(fabs(dw) / (ltol * pscale));
			if (nsub > ENG_LAT_MAX_SUB) {
				st = ENG_ERANGE;
				goto out;
			}
			capf += nsub < 1 ? 1 : nsub;
		}
	}
	fine = malloc(sizeof(double) * (size_t)capf);
	if (!fine) {
		st = ENG_ENOMEM;
		goto out;
	}
	for (int i = 0; i < nu; i++) {
		if (i > 0 && distributed && pscale > 0) {
			double dw = weight_below(m, g, pos[i - 1]) - weight_below(m, g, pos[i]);
			int nsub = (int)ceil(fabs(dw) / (ltol * pscale));
			for (int k = 1; k < nsub; k++)
				fine[nf++] = pos[i - 1] + (pos[i] - pos[i - 1]) * k / nsub;
		}
		fine[nf++] = pos[i];
	}
	ch = eng_chain_alloc(2, nf);
	if (!ch) {
		st = ENG_ENOMEM;
		goto out;
	}
	for (int i = 0; i < nf; i++)
		if ((st = eng_chain_set_position(ch, i, fine[i])))
			goto out;
	for (int i = 0; i + 1 < nf; i++) {
		double xm = 0.5 * (fine[i] + fine[i + 1]);
		int si = eng_model_section_at(m, xm);
		const eng_section *sec = &m->sections[si < 0 ? m->nsections - 1 : si];
		eng_beam_section p;
		eng_beam_section_props(m, sec, g, &p);
		double relief = distributed ? weight_below(m, g, xm) : 0.0;
		eng_beam b = {.length = fine[i + 1] - fine[i],
			      .ei = p.ei,
			      .ks = p.ks,
			      .mass = p.mass,
			      .rot = p.rot,
			      .spin = o->spin,
			      .whirl = o->whirl < 0 ? -1 : 1,
			      .curvature = kap,
			      .param = o->param};
		if (o->param == ENG_BEAM_LOAD) {
			b.load = -relief;
			b.load_rate = 1.0;
		} else {
			b.load = o->wob - relief;
		}
		if ((st = eng_chain_set_element(ch, i, eng_beam_dsm, eng_beam_shape, &b, sizeof b)) ||
		    (st = eng_chain_set_element_split(ch, i, eng_beam_split)))
			goto out;
	}
	if ((st = add_components(ch, m, o, fine, nf, tol)))
		goto out;
	if ((st = apply_end(ch, 0, &m->top.lateral, o)))
		goto out;
	eng_end_lateral bit = m->bit.lateral;
	bit.rotational_stiffness = 0; /* the bit end takes a lateral spring only (DESIGN 5.2) */
	if ((st = apply_end(ch, nf - 1, &bit, o)))
		goto out;
	if (m->bit.mass > 0) { /* eq. 4.11 */
		eng_lateral_node n = {.mass = m->bit.mass, .whirl = o->whirl, .param = o->param};
		if ((st = add_node_term(ch, nf - 1, &n)))
			goto out;
	}
	if ((st = eng_chain_set_master(ch, nf - 1)))
		goto out;
	for (int k = 0; k < nmasters; k++) {
		int node = find_node(fine, nf, fmin(fmax(master_at[k], 0), L), tol);
		if (node < 0 || (st = eng_chain_set_master(ch, node))) {
			st = st ? st : ENG_EINVAL;
			goto out;
		}
		if (master_node)
			master_node[k] = node;
	}
	*out = ch;
	ch = NULL;
out:
	eng_chain_free(ch);
	free(pos);
	free(fine);
	return st;
}

int eng_lateral_bit_stiffness(const eng_model *m, const eng_lateral_opts *o, double omega, unsigned flags,
			      eng_cplx *D4, int *order, eng_cplx *D2)
{
	eng_chain *ch = NULL;
	int st = eng_lateral_chain_alloc(m, o, NULL, 0, NULL, 0, &ch, NULL);
	if (st)
		return st;
	int n = eng_chain_order(ch), node, dof, wdof = -1, pdof = -1;
	if (n < 1 || n > 2) {
		st = ENG_EUNSUPPORTED;
		goto out;
	}
	eng_cplx Dg[4];
	if ((st = eng_chain_restrained(ch, omega, flags, Dg, NULL)))
		goto out;
	for (int k = 0; k < n; k++) {
		eng_chain_master_dof(ch, k, &node, &dof);
		if (dof == 0)
			wdof = k;
		else
			pdof = k;
	}
	if (wdof < 0) {
		st = ENG_EUNSUPPORTED; /* the bit's lateral displacement is fixed */
		goto out;
	}
	if (D4)
		memcpy(D4, Dg, sizeof(eng_cplx) * (size_t)(n * n));
	if (order)
		*order = n;
	if (D2) { /* eq. 4.15: zero bit moment eliminates the rotation */
		eng_cplx d = Dg[wdof + n * wdof];
		if (pdof >= 0) {
			eng_cplx dpp = Dg[pdof + n * pdof];
			if (cabs(dpp) == 0) {
				st = ENG_ESING;
				goto out;
			}
			d -= Dg[wdof + n * pdof] * Dg[pdof + n * wdof] / dpp;
		}
		*D2 = d;
	}
out:
	eng_chain_free(ch);
	return st;
}

typedef struct {
	const eng_model *m;
	const eng_lateral_opts *o;
} lat_build_ctx;

static int lat_build(void *ctx, const double *extra, int nextra, eng_chain **out)
{
	const lat_build_ctx *b = ctx;
	return eng_lateral_chain_alloc(b->m, b->o, NULL, 0, extra, nextra, out, NULL);
}

int eng_lateral_mode_shape(const eng_model *m, const eng_lateral_opts *o, double omega, int npts, double *at,
			   double *value, double *modal_mass)
{
	int st = ENG_OK, nextra = 0;
	double *extra = NULL;
	eng_chain *ch = NULL;
	eng_cplx *u = NULL;
	double mass = 0, L = eng_model_length(m);
	if (npts < 2)
		return ENG_EINVAL;
	/* The sample points are nodes: a mode confined between fixed nodes (a clamped-clamped
	 * span) then has nodal dofs, and the shape is read off the nodes directly. */
	extra = malloc(sizeof(double) * (size_t)(npts + ENG_LAT_MAX_POLE_SPLITS));
	if (!extra)
		return ENG_ENOMEM;
	for (int i = 0; i < npts; i++)
		extra[nextra++] = L * (double)i / (double)(npts - 1);
	lat_build_ctx bc = {m, o};
	st = eng_chain_mode_rebuild(lat_build, &bc, extra, nextra, ENG_LAT_MAX_POLE_SPLITS, omega, 0, &ch, &u,
				    modal_mass ? &mass : NULL);
	if (st)
		goto out;
	/* normalised by the peak of the exact shape inside every element: sample points that
	 * all fall on zero-displacement points (fixed ends, rigid stabilizers) are no trouble */
	double xp;
	eng_cplx peak;
	if ((st = eng_chain_shape_peak(ch, omega, ENG_UNDAMPED, u, 0, &xp, &peak)))
		goto out;
	double amax = fabs(creal(peak)), sgn = creal(peak) < 0 ? -1.0 : 1.0;
	if (!(amax > 0)) {
		st = ENG_ESING;
		goto out;
	}
	for (int i = 0; i < npts; i++) {
		double x = L * (double)i / (double)(npts - 1);
		eng_cplx v;
		if ((st = eng_chain_shape_at(ch, omega, ENG_UNDAMPED, u, x, 0, &v)))
			goto out;
		at[i] = x;
		value[i] = creal(v) * sgn / amax;
	}
	if (modal_mass)
		*modal_mass = mass / (amax * amax);
out:
	eng_chain_free(ch);
	free(u);
	free(extra);
	return st;
}

typedef struct {
	double omega;
	int whirl;
} lat_root;

static int cmp_root(const void *a, const void *b)
{
	const lat_root *x = a, *y = b;
	return (x->omega > y->omega) - (x->omega < y->omega);
}

int eng_modal_lateral(const eng_model *m, const eng_lateral_params *p, const eng_control *ctl,
		      eng_modal_result **out, int **whirl)
{
	int st = ENG_OK;
	eng_chain *ch = NULL;
	double *roots = NULL;
	lat_root *all = NULL;
	eng_modal_result *r = NULL;
	int *wh = NULL;
	*out = NULL;
	if (whirl)
		*whirl = NULL;
	if (!p || p->modes < 1 || p->shape_points < 2 || !isfinite(p->max_frequency) || !isfinite(p->rpm) ||
	    !isfinite(p->wob))
		return ENG_EINVAL;
	double spin = p->rpm * 2.0 * M_PI / 60.0;
	if (p->use_curvature && spin != 0)
		return ENG_EUNSUPPORTED; /* the curved element is in-plane (sec. 4.2.7 c) */
	int ndir = spin != 0 || p->both_whirls ? 2 : 1;
	roots = malloc(sizeof(double) * (size_t)p->modes);
	all = malloc(sizeof(lat_root) * (size_t)p->modes * 2);
	r = calloc(1, sizeof *r);
	if (!roots || !all || !r) {
		st = ENG_ENOMEM;
		goto out;
	}
	double wmax = p->max_frequency > 0 ? 2 * M_PI * p->max_frequency : 0;
	int nall = 0, below = 0;
	eng_lateral_opts o[2];
	for (int d = 0; d < ndir; d++) {
		o[d] = (eng_lateral_opts){.param = ENG_BEAM_FREQUENCY,
					  .spin = spin,
					  .whirl = d == 0 ? 1 : -1,
					  .wob = p->wob,
					  .axial_load = p->axial_load,
					  .use_curvature = p->use_curvature};
		if ((st = eng_lateral_chain_alloc(m, &o[d], NULL, 0, NULL, 0, &ch, NULL)))
			goto out;
		int z = 0;
		if ((st = eng_chain_count(ch, LAT_BUCKLED_OMEGA, &z)))
			goto out;
		if (z > 0) {
			/* Negative static stiffness: buckled under this WOB, unless the same count
			 * holds without any axial load (rigid-body modes of an unsupported string,
			 * which the root search reports at 0 Hz). */
			eng_lateral_opts o0 = o[d];
			eng_chain *c0 = NULL;
			int z0 = -1;
			o0.wob = 0;
			o0.axial_load = ENG_LOAD_UNIFORM;
			st = eng_lateral_chain_alloc(m, &o0, NULL, 0, NULL, 0, &c0, NULL);
			if (!st)
				st = eng_chain_count(c0, LAT_BUCKLED_OMEGA, &z0);
			eng_chain_free(c0);
			if (st)
				goto out;
			if (z0 != z) {
				st = ENG_EUNSUPPORTED;
				goto out;
			}
		}
		int n = 0, bl = 0;
		if ((st = eng_chain_roots(ch, wmax, p->modes, p->rtol, ctl, roots, &n, &bl)))
			goto out;
		below += bl;
		/* a root below LAT_BUCKLED_OMEGA is a rigid-body mode (checked above: the count
		 * there is that of the unloaded string): where rounding leaves the static
		 * stiffness's null pivots, not the physics, it is 0 */
		for (int k = 0; k < n; k++)
			all[nall++] = (lat_root){roots[k] < LAT_BUCKLED_OMEGA ? 0.0 : roots[k],
						 ndir == 2 ? o[d].whirl : 0};
		eng_chain_free(ch);
		ch = NULL;
	}
	qsort(all, (size_t)nall, sizeof *all, cmp_root);
	int n = nall < p->modes ? nall : p->modes;
	r->modes = calloc((size_t)(n ? n : 1), sizeof *r->modes);
	wh = calloc((size_t)(n ? n : 1), sizeof *wh);
	if (!r->modes || !wh) {
		st = ENG_ENOMEM;
		goto out;
	}
	r->max_frequency_hz =
	    p->max_frequency > 0 ? p->max_frequency : (n ? all[n - 1].omega / (2 * M_PI) : 0);
	r->count_below_max = p->max_frequency > 0 ? below : n;
	r->truncated = p->max_frequency > 0 && below > p->modes;
	for (int k = 0; k < n; k++) {
		if ((st = eng_control_check(ctl)))
			goto out;
		eng_mode *md = &r->modes[k];
		md->index = k + 1;
		md->npoints = p->shape_points;
		md->at_m = malloc(sizeof(double) * (size_t)p->shape_points);
		md->value = malloc(sizeof(double) * (size_t)p->shape_points);
		r->nmodes = k + 1;
		if (!md->at_m || !md->value) {
			st = ENG_ENOMEM;
			goto out;
		}
		wh[k] = all[k].whirl;
		int d = all[k].whirl < 0 ? 1 : 0;
		double mass = 0;
		if ((st = eng_lateral_mode_shape(m, &o[d], all[k].omega, p->shape_points, md->at_m, md->value,
						 &mass)))
			goto out;
		md->frequency_hz = all[k].omega / (2 * M_PI);
		md->modal_mass = mass;
		md->modal_stiffness = all[k].omega * all[k].omega * mass;
	}
	*out = r;
	r = NULL;
	if (whirl) {
		*whirl = wh;
		wh = NULL;
	}
out:
	eng_modal_result_free(r);
	eng_chain_free(ch);
	free(roots);
	free(all);
	free(wh);
	return st;
}
