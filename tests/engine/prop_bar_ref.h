/* tests/engine/prop_bar_ref.h: independent references for the axial bar chain of the property
 * tests (test_prop_bar): the exact transfer-matrix characteristic function and a fine-mesh
 * FEM with an exact Sturm count. Nothing here calls the engine.
 *
 * Exact function. State (u, N), N = EA u' the tension. A uniform section of length L maps
 * it by u(L) = u cos kL + N sin kL / (EA k), N(L) = -EA k u sin kL + N cos kL, k = w/c; a
 * lumped mass m at a node takes N -> N - w^2 m u; a shock sub (zero-length spring K) takes
 * u -> u + N / K. Top: fixed (u, N) = (0, 1); otherwise (1, kt - w^2 mt) (spring kt, mass mt
 * to ground, both 0: free). Bit residual: fixed u(L); otherwise N(L) + (kb - w^2 mb) u(L).
 * Transfer matrices have no poles, so F(w) is an entire function of w whose roots (simple:
 * a Sturm-Liouville problem) are sign changes; the state is renormalised by a positive
 * factor after every step, which keeps the sign.
 *
 * Sturm count. Linear elements with the mass matrix averaged between consistent and lumped
 * (dispersion O((kh)^4)): K - w^2 M is symmetric tridiagonal, and its number of negative
 * eigenvalues is the number of negative pivots of its LDL^T recursion (Sylvester): the
 * exact number of natural frequencies of the mesh below w. */
#ifndef PROP_BAR_REF_H
#define PROP_BAR_REF_H

#include <math.h>
#include <stdlib.h>

#define PB_MAX_SEG 24

typedef enum { PB_BAR, PB_SPRING, PB_MASS } pb_kind;

typedef struct {
	pb_kind kind;
	double L, EA, rhoA; /* PB_BAR */
	double k;	    /* PB_SPRING: N/m */
	double m;	    /* PB_MASS: kg at the node */
} pb_seg;

typedef struct {
	int nseg;
	pb_seg seg[PB_MAX_SEG];
	int top_fixed, bit_fixed;
	double kt, mt, kb, mb; /* end springs to ground and masses */
} pb_string;

static inline double pb_exact(const pb_string *s, double w)
{
	double u, N;
	if (s->top_fixed) {
		u = 0;
		N = 1;
	} else {
		u = 1;
		N = s->kt - w * w * s->mt;
	}
	for (int i = 0; i < s->nseg; i++) {
		const pb_seg *g = &s->seg[i];
		if (g->kind == PB_BAR) {
			double k = w * sqrt(g->rhoA / g->EA), z = k * g->L, sn = sin(z), cs = cos(z);
			double ek = g->EA * k;
			/* sin(kL)/(EA k) -> L/EA as k -> 0 */
			double s1 = fabs(z) < 1e-8 ? g->L / g->EA : sn / ek;
			double nu = u * cs + N * s1, nN = -ek * sn * u + N * cs;
			u = nu;
			N = nN;
		} else if (g->kind == PB_SPRING) {
			u += N / g->k;
		} else {
			N -= w * w * g->m * u;
		}
		double sc = fabs(u) * 1e9 + fabs(N); /* positive: keeps the sign of F */
		if (sc > 0) {
			u /= sc;
			N /= sc;
		}
	}
	return s->bit_fixed ? u : N + (s->kb - w * w * s->mb) * u;
}

/* The tridiagonal mesh: nodes carry diagonal K and M; consecutive nodes an off-diagonal. */
typedef struct {
	int n;
	double *kd, *ke, *md, *me;
} pb_mesh;

static inline void pb_mesh_free(pb_mesh *f)
{
	free(f->kd);
	free(f->ke);
	free(f->md);
	free(f->me);
}

/* Elements of at most h m in each bar, and at least PB_MIN_EL (a short bar against a soft
 * spring carries a mode whose mass the averaged matrix must still resolve). Returns 0 on
 * success. */
#define PB_MIN_EL 16
static inline int pb_nel(double L, double h)
{
	int ne = (int)ceil(L / h);
	return ne < PB_MIN_EL ? PB_MIN_EL : ne;
}

static inline int pb_mesh_build(const pb_string *s, double h, pb_mesh *f)
{
	int n = 1;
	for (int i = 0; i < s->nseg; i++)
		if (s->seg[i].kind == PB_BAR)
			n += pb_nel(s->seg[i].L, h);
		else if (s->seg[i].kind == PB_SPRING)
			n += 1;
	f->n = n;
	f->kd = calloc((size_t)n, sizeof(double));
	f->md = calloc((size_t)n, sizeof(double));
	f->ke = calloc((size_t)n, sizeof(double));
	f->me = calloc((size_t)n, sizeof(double));
	if (!f->kd || !f->md || !f->ke || !f->me)
		return -1;
	int j = 0;
	for (int i = 0; i < s->nseg; i++) {
		const pb_seg *g = &s->seg[i];
		if (g->kind == PB_MASS) {
			f->md[j] += g->m;
		} else if (g->kind == PB_SPRING) {
			f->kd[j] += g->k;
			f->kd[j + 1] += g->k;
			f->ke[j] -= g->k;
			j++;
		} else {
			int ne = pb_nel(g->L, h);
			double he = g->L / ne, ke = g->EA / he, m = g->rhoA * he;
			/* average of consistent (m/6 [2 1; 1 2]) and lumped (m/2 I) */
			double mdiag = 0.5 * (m / 3 + m / 2), moff = 0.5 * (m / 6);
			for (int e = 0; e < ne; e++, j++) {
				f->kd[j] += ke;
				f->kd[j + 1] += ke;
				f->ke[j] -= ke;
				f->md[j] += mdiag;
				f->md[j + 1] += mdiag;
				f->me[j] += moff;
			}
		}
	}
	f->kd[0] += s->kt;
	f->md[0] += s->mt;
	f->kd[n - 1] += s->kb;
	f->md[n - 1] += s->mb;
	return 0;
}

/* Natural frequencies of the mesh strictly below w (fixed ends drop their node). */
static inline int pb_mesh_count(const pb_mesh *f, const pb_string *s, double w)
{
	int lo = s->top_fixed ? 1 : 0, hi = s->bit_fixed ? f->n - 2 : f->n - 1, neg = 0;
	double d = 0, w2 = w * w;
	for (int i = lo; i <= hi; i++) {
		double a = f->kd[i] - w2 * f->md[i];
		if (i > lo) {
			double b = f->ke[i - 1] - w2 * f->me[i - 1];
			a -= b * b / d;
		}
		if (a == 0)
			a = -1e-300; /* exactly on an eigenvalue: the perturbation convention */
		neg += a < 0;
		d = a;
	}
	return neg;
}

#endif
