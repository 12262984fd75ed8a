/* engine/lat_buckling.c: buckling of the BHA (sec. 4.3, App. D): critical WOBs by the
 * Wittrick-Williams count of the beam-column chain with the load as eigen-parameter, the
 * buckled shapes, and the case of eq. 4.21 where the top section's length follows the WOB. */
#include "lateral.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>


void eng_buckling_result_free(eng_buckling_result *r)
{
	if (!r)
		return;
	for (int i = 0; i < r->nloads; i++) {
		free(r->loads[i].at_m);
		free(r->loads[i].value);
	}
	free(r->loads);
	free(r);
}

/* eq. 4.21: the model with section 0 (the top) as long as the WOB needs; components keep
 * their distance from the bit (those that fall above the new top are dropped). */
typedef struct {
	eng_model m;
	eng_section *sec;
	eng_component *comp;
	double w_fixed; /* buoyed weight of all but the top section, N */
	double q0;	/* buoyed weight per length of the top section, N/m */
	double g;
} follow_model;

static int follow_init(const eng_model *m, double g, follow_model *f)
{
	memset(f, 0, sizeof *f);
	if (m->nsections < 1)
		return ENG_EINVAL;
	f->sec = malloc(sizeof(eng_section) * (size_t)m->nsections);
	f->comp = malloc(sizeof(eng_component) * (size_t)(m->ncomponents ? m->ncomponents : 1));
	if (!f->sec || !f->comp)
		return ENG_ENOMEM;
	memcpy(f->sec, m->sections, sizeof(eng_section) * (size_t)m->nsections);
	f->m = *m;
	f->m.sections = f->sec;
	f->m.components = f->comp;
	f->g = g;
	for (int i = 0; i < m->nsections; i++) {
		eng_beam_section p;
		eng_beam_section_props(m, &m->sections[i], g, &p);
		if (i == 0)
			f->q0 = p.weight;
		else
			f->w_fixed += p.weight * m->sections[i].length;
	}
	return f->q0 > 0 ? ENG_OK : ENG_EINVAL;
}

static void follow_free(follow_model *f)
{
	free(f->sec);
	free(f->comp);
}

/* Sets the top length for WOB `load`; returns ENG_ERANGE when the WOB is below the weight of
 * the fixed sections (no top section left). */
static int follow_set(follow_model *f, const eng_model *m, double load)
{
	double L0 = (load - f->w_fixed) / f->q0;
	if (!(L0 > 1e-6 * m->sections[0].length))
		return ENG_ERANGE;
	double shift = L0 - m->sections[0].length;
	f->sec[0].length = L0;
	int n = 0;
	for (int k = 0; k < m->ncomponents; k++) {
		eng_component c = m->components[k];
		c.at += shift;
		if (c.at < 0)
			continue;
		f->comp[n++] = c;
	}
	f->m.ncomponents = n;
	return ENG_OK;
}

static int follow_count(follow_model *f, const eng_model *m, const eng_lateral_opts *o, double load,
			int *count)
{
	eng_chain *ch = NULL;
	int st = follow_set(f, m, load);
	if (!st)
		st = eng_lateral_chain_alloc(&f->m, o, NULL, 0, NULL, 0, &ch, NULL);
	if (!st)
		st = eng_chain_count(ch, load, count);
	eng_chain_free(ch);
	return st;
}

/* eq. 4.21 roots. Increasing the WOB raises the compression of every existing point and
 * lengthens the string at its top; neither can raise the energy of a shape of the shorter
 * string carried over to the longer one (extended by zero under a clamped top, rigidly under
 * a free top, at constant displacement under a guided top: no bending or shear in the added
 * piece, and its compression only lowers the energy), so by min-max the count of negative
 * eigenvalues J(WOB) of the string built for that WOB is non-decreasing: its steps are the
 * critical loads, found by bisection of the count. A pinned or spring top has no such
 * extension, so eq. 4.21 refuses it (ENG_EUNSUPPORTED). */
static int follow_roots(const eng_model *m, const eng_buckling_params *p, const eng_lateral_opts *o,
			const eng_control *ctl, double *roots, int *nroots, int *below)
{
	follow_model f;
	int st = follow_init(m, o->g, &f);
	if (st)
		goto out;
	double lo = f.w_fixed + 1e-6 * m->sections[0].length * f.q0 * 2.0;
	int c0 = 0, want = p->loads;
	if ((st = follow_count(&f, m, o, lo, &c0)))
		goto out;
	/* loads below the lightest feasible WOB (a top section of zero length) cannot be
	 * reached by this geometry: the search starts above them */
	double hi = fmax(2.0 * lo, 1.0);
	int chi = 0;
	if (p->max_load > 0) {
		hi = p->max_load;
		if (!(hi > lo)) {
			*nroots = 0;
			*below = 0;
			goto out;
		}
		if ((st = follow_count(&f, m, o, hi, &chi)))
			goto out;
		*below = chi - c0;
		if (chi - c0 < want)
			want = chi - c0;
	} else {
		for (int i = 0;; i++) {
			if ((st = eng_control_check(ctl)))
				goto out;
			if ((st = follow_count(&f, m, o, hi, &chi)))
				goto out;
			if (chi - c0 >= want)
				break;
			if (i == ENG_BUCK_MAX_DOUBLINGS || hi > ENG_BUCK_LOAD_CEILING) {
				st = ENG_ERANGE;
				goto out;
			}
			hi *= 2;
		}
		*below = chi - c0;
	}
	double rtol = p->rtol > 0 ? p->rtol : 1e-10;
	double a = lo;
	for (int k = 0; k < want; k++) {
		double l = a, h = hi;
		int it = 0;
		for (; it < ENG_BUCK_MAX_BISECT && h - l > rtol * h; it++) {
			if ((st = eng_control_check(ctl)))
				goto out;
			double mid = 0.5 * (l + h);
			int cm;
			if ((st = follow_count(&f, m, o, mid, &cm)))
				goto out;
			if (cm - c0 >= k + 1)
				h = mid;
			else
				l = mid;
		}
		if (it == ENG_BUCK_MAX_BISECT) {
			st = ENG_EMAXITER;
			goto out;
		}
		roots[k] = 0.5 * (l + h);
		a = l; /* the next load is not below this one */
		eng_control_progress(ctl, 0.8 * (k + 1) / want);
	}
	*nroots = want;
out:
	follow_free(&f);
	return st;
}

/* A load above the first `want` critical loads of the chain, for eng_chain_roots: from the
 * Euler load of the whole string clamped-free with its stiffest section (pi^2 EI / (4 L^2)),
 * doubled (or halved) by the count until J(top) >= want > J(top / 2). A bracket from where
 * the loads are instead of from 1 N: a handful of counts instead of twenty. */
static int load_bracket(eng_chain *ch, const eng_model *m, int want, const eng_control *ctl, double *top)
{
	int st = ENG_OK, J = 0;
	double ei = 0, L = eng_model_length(m);
	for (int i = 0; i < m->nsections; i++) {
		eng_beam_section b;
		eng_beam_section_props(m, &m->sections[i], ENG_STANDARD_GRAVITY, &b);
		ei = fmax(ei, b.ei);
	}
	double t = L > 0 && ei > 0 ? M_PI * M_PI * ei / (4 * L * L) : 1.0;
	if ((st = eng_chain_count(ch, t, &J)))
		goto out;
	int up = J < want;
	for (int i = 0;; i++) {
		if ((st = eng_control_check(ctl)))
			goto out;
		if (i == ENG_BUCK_MAX_DOUBLINGS || t > ENG_BUCK_LOAD_CEILING || t < 1e-6) {
			st = up ? ENG_ERANGE : ENG_OK; /* halved to nothing: t bounds them all */
			goto out;
		}
		double nt = up ? 2 * t : 0.5 * t;
		int nj;
		if ((st = eng_chain_count(ch, nt, &nj)))
			goto out;
		if (up) {
			t = nt;
			if (nj >= want)
				break;
		} else {
			if (nj < want)
				break;
			t = nt;
		}
	}
out:
	*top = t;
	return st;
}

static int shape_into(const eng_model *m, const eng_lateral_opts *o, double load, int npts,
		      eng_buckling_mode *bm)
{
	bm->npoints = npts;
	bm->at_m = malloc(sizeof(double) * (size_t)npts);
	bm->value = malloc(sizeof(double) * (size_t)npts);
	if (!bm->at_m || !bm->value)
		return ENG_ENOMEM;
	return eng_lateral_mode_shape(m, o, load, npts, bm->at_m, bm->value, NULL);
}

int eng_buckling(const eng_model *m, const eng_buckling_params *p, const eng_control *ctl,
		 eng_buckling_result **out)
{
	int st = ENG_OK;
	eng_chain *ch = NULL;
	double *roots = NULL;
	eng_buckling_result *r = NULL;
	follow_model f = {0};
	*out = NULL;
	if (!p || p->loads < 1 || p->loads > ENG_BUCK_MAX_LOADS || p->shape_points < 2 || !isfinite(p->max_load))
		return p && p->loads > ENG_BUCK_MAX_LOADS ? ENG_ERANGE : ENG_EINVAL;
	if ((st = eng_model_check(m)))
		return st;
	eng_lateral_bc top = m->top.lateral.kind;
	if (p->top_follows_wob && top != ENG_LAT_CLAMPED && top != ENG_LAT_FREE && top != ENG_LAT_GUIDED)
		return ENG_EUNSUPPORTED;
	eng_lateral_opts o = {.param = ENG_BEAM_LOAD,
			      .whirl = 1,
			      .g = ENG_STANDARD_GRAVITY,
			      .axial_load = p->top_follows_wob ? ENG_LOAD_DISTRIBUTED : p->axial_load};
	roots = malloc(sizeof(double) * (size_t)p->loads);
	r = calloc(1, sizeof *r);
	if (!roots || !r) {
		st = ENG_ENOMEM;
		goto out;
	}
	int n = 0, below = 0;
	if (p->top_follows_wob) {
		st = follow_roots(m, p, &o, ctl, roots, &n, &below);
	} else {
		double lim = p->max_load;
		if (!(st = eng_lateral_chain_alloc(m, &o, NULL, 0, NULL, 0, &ch, NULL)) && !(lim > 0))
			st = load_bracket(ch, m, p->loads, ctl, &lim);
		if (!st)
			st = eng_chain_roots(ch, lim, p->loads, p->rtol, ctl, roots, &n, &below);
	}
	if (st)
		goto out;
	r->loads = calloc((size_t)(n ? n : 1), sizeof *r->loads);
	if (!r->loads) {
		st = ENG_ENOMEM;
		goto out;
	}
	r->count_below_max = p->max_load > 0 ? below : n;
	if (p->top_follows_wob && (st = follow_init(m, o.g, &f)))
		goto out;
	for (int k = 0; k < n; k++) {
		if ((st = eng_control_check(ctl)))
			goto out;
		eng_buckling_mode *bm = &r->loads[k];
		bm->index = k + 1;
		bm->load_n = roots[k];
		bm->top_length_m = m->sections[0].length;
		r->nloads = k + 1;
		const eng_model *mk = m;
		if (p->top_follows_wob) {
			if ((st = follow_set(&f, m, roots[k])))
				goto out;
			bm->top_length_m = f.sec[0].length;
			mk = &f.m;
		}
		if ((st = shape_into(mk, &o, roots[k], p->shape_points, bm)))
			goto out;
	}
	*out = r;
	r = NULL;
out:
	follow_free(&f);
	eng_buckling_result_free(r);
	eng_chain_free(ch);
	free(roots);
	return st;
}
