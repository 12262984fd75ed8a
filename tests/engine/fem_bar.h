/* tests/engine/fem_bar.h: an independent fine-mesh finite element reference for the axial
 * (or torsional) bar chain, written for the tests: linear two-node elements, HHT-alpha time
 * integration (alpha = 0 is Newmark's average acceleration) and a harmonic solve.
 *
 * Independence: nothing here calls the engine. The mass matrix is the average of the
 * consistent and the lumped matrix, whose dispersion error is O((kh)^4) instead of O((kh)^2)
 * for either alone (a classical result for linear elements), so a mesh of 0.25-0.5 m is
 * converged to ~1e-6 at the frequencies of a drillstring. The distributed viscous damping c
 * (N s/m2, DESIGN 3.1) uses the same mixed matrix: C_e = (c/rhoA) M_e.
 * Torsion is the same equations with GJ, rho J and the torsional damping in place of EA,
 * rho A and c. All matrices are symmetric tridiagonal, solved with LAPACK's tridiagonal
 * routines. Header-only (static functions) so that each test binary includes it. */
#ifndef FEM_BAR_H
#define FEM_BAR_H

#include <complex.h>
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef enum { FEM_SEG_BAR, FEM_SEG_SPRING } fem_seg_kind;

/* A uniform segment of the string (top to bit): a bar of length L with stiffness EA (N),
 * inertia rhoA (kg/m) and distributed damping c (N s/m2); or a zero-length spring-damper
 * k (N/m), cs (N s/m) between two nodes (a shock sub). */
typedef struct {
	fem_seg_kind kind;
	double L, EA, rhoA, c;
	double k, cs;
} fem_seg;

typedef struct {
	int nn;		 /* nodes; node 0 at the top, node nn-1 at the bit */
	double *x;	 /* node positions (m) */
	double *md, *me; /* mass matrix: diagonal (nn), off-diagonal (nn-1) */
	double *cd, *ce; /* damping matrix */
	double *kd, *ke; /* stiffness matrix */
	/* per element (nn-1): its 2x2 matrices as (diag, off) pairs; elements are symmetric
	 * with equal diagonals */
	double *emd, *emo, *ecd, *eco, *ekd, *eko;
} fem_bar;

/* Builds the mesh: segments top to bit with elements of at most h metres, a top mass mt on a
 * spring kt and damper ct to ground at node 0, a bit mass mb at the last node.
 * Returns 0 on success. */
static inline int fem_bar_build(fem_bar *f, const fem_seg *seg, int nseg, double h, double mt, double kt,
				double ct, double mb)
{
	memset(f, 0, sizeof *f);
	int nel = 0;
	for (int s = 0; s < nseg; s++)
		nel += seg[s].kind == FEM_SEG_BAR ? (int)ceil(seg[s].L / h - 1e-9) : 1;
	int nn = nel + 1;
	f->nn = nn;
	f->x = calloc((size_t)nn, sizeof(double));
	double **all[] = {&f->md, &f->cd, &f->kd};
	for (int i = 0; i < 3; i++)
		*all[i] = calloc((size_t)nn, sizeof(double));
	double **offs[] = {&f->me, &f->ce, &f->ke, &f->emd, &f->emo, &f->ecd, &f->eco, &f->ekd, &f->eko};
	for (int i = 0; i < 9; i++)
		*offs[i] = calloc((size_t)nel + 1, sizeof(double));
	if (!f->x || !f->md || !f->cd || !f->kd || !f->eko)
		return -1;
	int e = 0;
	double x = 0;
	for (int s = 0; s < nseg; s++) {
		int ne = seg[s].kind == FEM_SEG_BAR ? (int)ceil(seg[s].L / h - 1e-9) : 1;
		for (int j = 0; j < ne; j++, e++) {
			double kd, md, mo, cdg, co;
			if (seg[s].kind == FEM_SEG_BAR) {
				double he = seg[s].L / ne;
				kd = seg[s].EA / he;
				/* average of consistent (h/6 [2 1;1 2]) and lumped (h/2 I) */
				md = seg[s].rhoA * he * 5.0 / 12.0;
				mo = seg[s].rhoA * he * 1.0 / 12.0;
				cdg = seg[s].c * he * 5.0 / 12.0;
				co = seg[s].c * he * 1.0 / 12.0;
				x += he;
			} else {
				kd = seg[s].k;
				md = mo = 0;
				cdg = seg[s].cs;
				co = -seg[s].cs;
			}
			f->x[e + 1] = x;
			f->ekd[e] = kd;
			f->eko[e] = -kd;
			f->emd[e] = md;
			f->emo[e] = mo;
			f->ecd[e] = cdg;
			f->eco[e] = co;
			f->kd[e] += kd;
			f->kd[e + 1] += kd;
			f->ke[e] = -kd;
			f->md[e] += md;
			f->md[e + 1] += md;
			f->me[e] = mo;
			f->cd[e] += cdg;
			f->cd[e + 1] += cdg;
			f->ce[e] = co;
		}
	}
	f->md[0] += mt;
	f->kd[0] += kt;
	f->cd[0] += ct;
	f->md[nn - 1] += mb;
	return 0;
}

static inline void fem_bar_free(fem_bar *f)
{
	double *p[] = {f->x,   f->md,  f->me,  f->cd,  f->ce,  f->kd, f->ke,
		       f->emd, f->emo, f->ecd, f->eco, f->ekd, f->eko};
	for (size_t i = 0; i < sizeof p / sizeof p[0]; i++)
		free(p[i]);
	memset(f, 0, sizeof *f);
}

/* Node nearest to position x. */
static inline int fem_bar_node(const fem_bar *f, double x)
{
	int best = 0;
	for (int i = 1; i < f->nn; i++)
		if (fabs(f->x[i] - x) < fabs(f->x[best] - x))
			best = i;
	return best;
}

/* y = A v for a symmetric tridiagonal A (d, e). */
static inline void fem_tri_mul(int n, const double *d, const double *e, const double *v, double *y)
{
	for (int i = 0; i < n; i++) {
		double s = d[i] * v[i];
		if (i > 0)
			s += e[i - 1] * v[i - 1];
		if (i < n - 1)
			s += e[i] * v[i + 1];
		y[i] = s;
	}
}

/* Internal force (tension positive) at the top end of element e (between node e and e+1)
 * from the element's consistent end force: f_top = K_e u + C_e v + M_e a (first row) is the
 * force the rest of the string applies on the element's top end, and the tension there is
 * -f_top. Using the end force (inertia included) instead of EA (u1-u0)/h makes the nodal
 * force accurate to the mesh's order rather than O(h). */
static inline double fem_bar_tension_top(const fem_bar *f, int e, const double *u, const double *v,
					 const double *a)
{
	double ft = f->ekd[e] * u[e] + f->eko[e] * u[e + 1] + f->ecd[e] * v[e] + f->eco[e] * v[e + 1] +
		    f->emd[e] * a[e] + f->emo[e] * a[e + 1];
	return -ft;
}

/* Tension at the bottom end of element e: the force on its bottom end (second row). */
static inline double fem_bar_tension_bottom(const fem_bar *f, int e, const double *u, const double *v,
					    const double *a)
{
	return f->eko[e] * u[e] + f->ekd[e] * u[e + 1] + f->eco[e] * v[e] + f->ecd[e] * v[e + 1] +
	       f->emo[e] * a[e] + f->emd[e] * a[e + 1];
}

/* Per-step observer: called after every step with the time and the state. */
typedef void (*fem_observer)(void *ctx, int step, double t, const fem_bar *f, const double *u,
			     const double *v, const double *a);
typedef double (*fem_load)(void *ctx, double t);

/* HHT-alpha (Hilber, Hughes, Taylor 1977), alpha in [-1/3, 0], gamma = 1/2 - alpha,
 * beta = (1 - alpha)^2 / 4, from rest, a point load load(t) at node `node` (positive down).
 *   M a1 + (1+alpha)(C v1 + K u1) - alpha (C v0 + K u0) = (1+alpha) F1 - alpha F0.
 * Unconditionally stable, second order; alpha = 0 is the trapezoidal rule (no numerical
 * dissipation). Calls obs at step 0 (t = 0) and after each of the nsteps steps.
 * Returns 0 on success. */
static inline int fem_bar_hht(const fem_bar *f, double alpha, double dt, int nsteps, int node, fem_load load,
			      void *lctx, fem_observer obs, void *octx)
{
	int n = f->nn, rc = -1;
	double gam = 0.5 - alpha, beta = 0.25 * (1 - alpha) * (1 - alpha);
	double *u = calloc((size_t)n, sizeof(double)), *v = calloc((size_t)n, sizeof(double));
	double *a = calloc((size_t)n, sizeof(double)), *us = calloc((size_t)n, sizeof(double));
	double *vs = calloc((size_t)n, sizeof(double)), *r = calloc((size_t)n, sizeof(double));
	double *t1 = calloc((size_t)n, sizeof(double)), *sd = calloc((size_t)n, sizeof(double));
	double *se = calloc((size_t)n, sizeof(double));
	if (!u || !v || !a || !us || !vs || !r || !t1 || !sd || !se)
		goto out;
	double s1 = (1 + alpha) * gam * dt, s2 = (1 + alpha) * beta * dt * dt;
	for (int i = 0; i < n; i++)
		sd[i] = f->md[i] + s1 * f->cd[i] + s2 * f->kd[i];
	for (int i = 0; i < n - 1; i++)
		se[i] = f->me[i] + s1 * f->ce[i] + s2 * f->ke[i];
	if (LAPACKE_dpttrf(n, sd, se) != 0)
		goto out;
	double F0 = load(lctx, 0.0);
	/* initial acceleration: the tests start from F(0) = 0 (or massless nodes are unloaded) */
	if (F0 != 0 && f->md[node] > 0) {
		double *md = calloc((size_t)n, sizeof(double)), *me = calloc((size_t)n, sizeof(double));
		if (!md || !me) {
			free(md);
			free(me);
			goto out;
		}
		memcpy(md, f->md, sizeof(double) * (size_t)n);
		memcpy(me, f->me, sizeof(double) * (size_t)(n - 1));
		a[node] = F0;
		int bad = LAPACKE_dpttrf(n, md, me) != 0 ||
			  LAPACKE_dpttrs(LAPACK_COL_MAJOR, n, 1, md, me, a, n) != 0;
		free(md);
		free(me);
		if (bad)
			goto out;
	}
	if (obs)
		obs(octx, 0, 0.0, f, u, v, a);
	for (int s = 1; s <= nsteps; s++) {
		double t = s * dt;
		double F1 = load(lctx, t);
		for (int i = 0; i < n; i++) {
			us[i] = u[i] + dt * v[i] + dt * dt * (0.5 - beta) * a[i];
			vs[i] = v[i] + dt * (1 - gam) * a[i];
		}
		/* r = (1+a)F1 - aF0 - (1+a)(C vs + K us) + a (C v + K u) */
		for (int i = 0; i < n; i++)
			r[i] = 0;
		r[node] = (1 + alpha) * F1 - alpha * F0;
		fem_tri_mul(n, f->cd, f->ce, vs, t1);
		for (int i = 0; i < n; i++)
			r[i] -= (1 + alpha) * t1[i];
		fem_tri_mul(n, f->kd, f->ke, us, t1);
		for (int i = 0; i < n; i++)
			r[i] -= (1 + alpha) * t1[i];
		if (alpha != 0) {
			fem_tri_mul(n, f->cd, f->ce, v, t1);
			for (int i = 0; i < n; i++)
				r[i] += alpha * t1[i];
			fem_tri_mul(n, f->kd, f->ke, u, t1);
			for (int i = 0; i < n; i++)
				r[i] += alpha * t1[i];
		}
		if (LAPACKE_dpttrs(LAPACK_COL_MAJOR, n, 1, sd, se, r, n) != 0)
			goto out;
		for (int i = 0; i < n; i++) {
			a[i] = r[i];
			u[i] = us[i] + beta * dt * dt * a[i];
			v[i] = vs[i] + gam * dt * a[i];
		}
		F0 = F1;
		if (obs)
			obs(octx, s, t, f, u, v, a);
	}
	rc = 0;
out:
	free(u);
	free(v);
	free(a);
	free(us);
	free(vs);
	free(r);
	free(t1);
	free(sd);
	free(se);
	return rc;
}

/* Harmonic response (e^{i w t}) to a unit load at node `node`: (K - w^2 M + i w C) u = e_node.
 * u: nn complex values. Returns 0 on success. */
static inline int fem_bar_harmonic(const fem_bar *f, double w, int node, double complex *u)
{
	int n = f->nn;
	double complex *dl = malloc(sizeof(double complex) * (size_t)n);
	double complex *d = malloc(sizeof(double complex) * (size_t)n);
	double complex *du = malloc(sizeof(double complex) * (size_t)n);
	int rc = -1;
	if (!dl || !d || !du)
		goto out;
	for (int i = 0; i < n; i++) {
		d[i] = f->kd[i] - w * w * f->md[i] + I * w * f->cd[i];
		u[i] = i == node ? 1 : 0;
	}
	for (int i = 0; i < n - 1; i++)
		dl[i] = du[i] = f->ke[i] - w * w * f->me[i] + I * w * f->ce[i];
	if (LAPACKE_zgtsv(LAPACK_COL_MAJOR, n, 1, (lapack_complex_double *)dl, (lapack_complex_double *)d,
			  (lapack_complex_double *)du, (lapack_complex_double *)u, n) != 0)
		goto out;
	rc = 0;
out:
	free(dl);
	free(d);
	free(du);
	return rc;
}

/* Tension at the top end of element e in a harmonic solution u at w. */
static inline double complex fem_bar_harmonic_tension_top(const fem_bar *f, int e, double w,
							  const double complex *u)
{
	double complex ft = (f->ekd[e] + I * w * f->ecd[e] - w * w * f->emd[e]) * u[e] +
			    (f->eko[e] + I * w * f->eco[e] - w * w * f->emo[e]) * u[e + 1];
	return -ft;
}

#endif
