/* engine/idsm.c: the improved dynamic stiffness method on a chain of exact elements
 * (chapter 2, DESIGN 3.1): exact condensation of the slave nodes node by node (Schur
 * complements of element dynamic stiffness matrices, eq. 2.15-2.19 done without transfer
 * matrix products), Wittrick-Williams counting, root refinement, mode recovery.
 *
 * Condensation sweep: walking from the top node to the bit, an "active" two-port Q couples
 * the last master L to the current node j. At a slave j the next element E(j, j+1) is
 * attached and node j is eliminated:
 *   A = Q22 + E11 (free dofs of j),  Q11 -= Q12 A^-1 Q21,  Q12 = -Q12 A^-1 E12,
 *   Q21 = -E21 A^-1 Q21,  Q22 = E22 - E21 A^-1 E12.
 * At a master, Q is scattered into the restrained matrix and a new two-port starts. By
 * Sylvester's law of inertia the negative eigenvalues of the eliminated pivots A plus those
 * of the restrained matrix are the negative eigenvalues of the whole nodal matrix, which
 * with the element clamped-clamped counts J0 gives the Wittrick-Williams count. */
#include "idsm.h"

#include "band.h"

#include <float.h>
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define ND ENG_MAX_ND
#define RIGID_FRACTION 1e-7 /* roots below this fraction of the band are rigid-body (0) */
#define GOLDEN_T 0.3819660112501051 /* split fraction: its pieces' poles are irrational
				       multiples of the whole element's, never a coincidence */
#define POLE_FILTER 100.0  /* |D| below this times its static |D(0)|: no pole near */
#define POLE_PROBE 1e-8    /* relative step of the pole probe: D changing by POLE_JUMP over
			      it means a pole within ~1e-6 relative (|D| ~ 1/distance) */
#define POLE_JUMP 0.01
#define SHAPE_SCAN 8        /* scan points per half wave of an element (peak search) */
#define SHAPE_SCAN_MAX 4096 /* scan points of one element at most */
#define SHAPE_GOLDEN_ITER 80 /* 0.618^80: far below the 1e-9 stop */
#define RIGID_TOL 1e-11    /* eigenvalue of D (relative to the largest element entry) that
			      round-off cannot tell from zero: a rigid-body mode at omega ~ 0 */

typedef struct {
	eng_element_dsm_fn dsm;
	eng_element_shape_fn shape;
	void *data;
	size_t size;
	/* Pole handling (eng_chain_set_element_split): the element's two pieces at GOLDEN_T,
	 * used in place of it wherever omega sits near one of its clamped-clamped frequencies,
	 * and its static scale max |D(0)|. */
	void *piece[2];
	double scale0;
} chain_elem;

typedef struct {
	int node;
	eng_nodal_fn fn;
	void *data;
	int next; /* the next nodal term of the same node, or -1 */
} chain_nodal;

struct eng_chain {
	int nd, nn;
	double *x;
	chain_elem *el;
	chain_nodal *nod;
	int nnod, capnod;
	int *nhead, *ntail; /* per node: first and last nodal term, or -1 */
	unsigned *fixed;
	unsigned char *master;
	int pole_elem;
	double escale; /* largest |element entry| of the last sweep (round-off scale) */
	double rigid_floor; /* eng_chain_roots: counts at or below it take the rigid rule */
	/* workspace */
	eng_cplx *dg;  /* restrained matrix scratch for counting */
	int dg_cap;
};

eng_chain *eng_chain_alloc(int nd, int nnodes)
{
	if (nd < 1 || nd > ND || nnodes < 1)
		return NULL;
	eng_chain *c = calloc(1, sizeof *c);
	if (!c)
		return NULL;
	c->nd = nd;
	c->nn = nnodes;
	c->pole_elem = -1;
	c->x = calloc((size_t)nnodes, sizeof *c->x);
	c->el = calloc((size_t)nnodes, sizeof *c->el);
	c->fixed = calloc((size_t)nnodes, sizeof *c->fixed);
	c->master = calloc((size_t)nnodes, sizeof *c->master);
	c->nhead = malloc(sizeof(int) * (size_t)nnodes);
	c->ntail = malloc(sizeof(int) * (size_t)nnodes);
	if (!c->x || !c->el || !c->fixed || !c->master || !c->nhead || !c->ntail) {
		eng_chain_free(c);
		return NULL;
	}
	for (int j = 0; j < nnodes; j++)
		c->nhead[j] = c->ntail[j] = -1;
	return c;
}

void eng_chain_free(eng_chain *c)
{
	if (!c)
		return;
	if (c->el)
		for (int i = 0; i < c->nn; i++) {
			free(c->el[i].data);
			free(c->el[i].piece[0]);
			free(c->el[i].piece[1]);
		}
	for (int i = 0; i < c->nnod; i++)
		free(c->nod[i].data);
	free(c->nod);
	free(c->el);
	free(c->x);
	free(c->fixed);
	free(c->master);
	free(c->nhead);
	free(c->ntail);
	free(c->dg);
	free(c);
}

int eng_chain_nd(const eng_chain *c) { return c->nd; }
int eng_chain_nnodes(const eng_chain *c) { return c->nn; }

int eng_chain_set_position(eng_chain *c, int node, double x)
{
	if (node < 0 || node >= c->nn || !isfinite(x))
		return ENG_EINVAL;
	c->x[node] = x;
	return ENG_OK;
}

double eng_chain_position(const eng_chain *c, int node)
{
	return (node >= 0 && node < c->nn) ? c->x[node] : NAN;
}

static void *dup_data(const void *data, size_t size)
{
	void *p = malloc(size ? size : 1);
	if (p && size)
		memcpy(p, data, size);
	return p;
}

int eng_chain_set_element(eng_chain *c, int i, eng_element_dsm_fn dsm, eng_element_shape_fn shape,
			  const void *data, size_t size)
{
	if (i < 0 || i >= c->nn - 1 || !dsm)
		return ENG_EINVAL;
	void *p = dup_data(data, size);
	if (!p)
		return ENG_ENOMEM;
	free(c->el[i].data);
	free(c->el[i].piece[0]);
	free(c->el[i].piece[1]);
	c->el[i] = (chain_elem){.dsm = dsm, .shape = shape, .data = p, .size = size};
	return ENG_OK;
}

/* max |a_i|: the largest x^2 + y^2 and one square root (cabs's scaling per entry showed in
 * the profile of the counts), cabs when the squares leave the normal range */
static double max_abs(const eng_cplx *a, int n)
{
	double m = 0;
	for (int i = 0; i < n; i++) {
		double x = creal(a[i]), y = cimag(a[i]), s = x * x + y * y;
		m = s > m ? s : m;
	}
	if (m < DBL_MAX && m > 1e-290)
		return sqrt(m);
	m = 0;
	for (int i = 0; i < n; i++)
		m = fmax(m, cabs(a[i]));
	return m;
}

int eng_chain_set_element_split(eng_chain *c, int i, eng_element_split_fn split)
{
	if (i < 0 || i >= c->nn - 1 || !split || !c->el[i].dsm)
		return ENG_EINVAL;
	chain_elem *e = &c->el[i];
	void *l = dup_data(e->data, e->size), *r = dup_data(e->data, e->size);
	int st = (l && r) ? split(e->data, GOLDEN_T, l, r) : ENG_ENOMEM;
	if (st) {
		free(l);
		free(r);
		return st;
	}
	free(e->piece[0]);
	free(e->piece[1]);
	e->piece[0] = l;
	e->piece[1] = r;
	eng_cplx D[4 * ND * ND];
	int n2 = 2 * c->nd;
	memset(D, 0, sizeof(eng_cplx) * (size_t)(n2 * n2));
	e->scale0 = e->dsm(e->data, 0, ENG_UNDAMPED, D, NULL, NULL) ? 0 : max_abs(D, n2 * n2);
	return ENG_OK;
}

/* Is element j's D at omega (status st_dsm, matrix E when st_dsm is ENG_OK) within about
 * 1e-6 (relative) of one of its poles, its clamped-clamped frequencies? Near a pole D ~
 * R / (omega - omega_p): a pivot that holds it and the Schur complement that subtracts it
 * again lose every digit (the count and the eigenvalue of a root that coincides with the
 * pole are then noise). Only elements that can be split are asked. */
static int near_pole(const eng_chain *c, int j, double omega, unsigned flags, int st_dsm, const eng_cplx *E)
{
	const chain_elem *e = &c->el[j];
	int n2 = 2 * c->nd;
	if (!e->piece[0])
		return 0;
	if (st_dsm)
		return st_dsm == ENG_ESING;
	if (omega == 0)
		return 0;
	double s = max_abs(E, n2 * n2);
	if (e->scale0 > 0 && s <= POLE_FILTER * e->scale0)
		return 0;
	eng_cplx E2[4 * ND * ND];
	memset(E2, 0, sizeof(eng_cplx) * (size_t)(n2 * n2));
	if (e->dsm(e->data, omega * (1 + POLE_PROBE), flags, E2, NULL, NULL))
		return 1;
	for (int k = 0; k < n2 * n2; k++)
		E2[k] -= E[k];
	return max_abs(E2, n2 * n2) > POLE_JUMP * s;
}

int eng_chain_element_dsm(const eng_chain *c, int i, double omega, unsigned flags, eng_cplx *D,
			  eng_cplx *dD)
{
	if (i < 0 || i >= c->nn - 1 || !D || !c->el[i].dsm)
		return ENG_EINVAL;
	return c->el[i].dsm(c->el[i].data, omega, flags, D, dD, NULL);
}

int eng_chain_add_nodal(eng_chain *c, int node, eng_nodal_fn fn, const void *data, size_t size)
{
	if (node < 0 || node >= c->nn || !fn)
		return ENG_EINVAL;
	if (c->nnod == c->capnod) {
		int cap = c->capnod ? 2 * c->capnod : 8;
		chain_nodal *n = realloc(c->nod, (size_t)cap * sizeof *n);
		if (!n)
			return ENG_ENOMEM;
		c->nod = n;
		c->capnod = cap;
	}
	void *p = dup_data(data, size);
	if (!p)
		return ENG_ENOMEM;
	c->nod[c->nnod] = (chain_nodal){node, fn, p, -1};
	if (c->ntail[node] >= 0)
		c->nod[c->ntail[node]].next = c->nnod;
	else
		c->nhead[node] = c->nnod;
	c->ntail[node] = c->nnod++;
	return ENG_OK;
}

int eng_chain_fix(eng_chain *c, int node, unsigned mask)
{
	if (node < 0 || node >= c->nn)
		return ENG_EINVAL;
	c->fixed[node] |= mask & ((1u << c->nd) - 1u);
	return ENG_OK;
}

int eng_chain_set_master(eng_chain *c, int node)
{
	if (node < 0 || node >= c->nn)
		return ENG_EINVAL;
	c->master[node] = 1;
	return ENG_OK;
}

static int free_dofs(const eng_chain *c, int node, int *idx)
{
	int m = 0;
	for (int d = 0; d < c->nd; d++)
		if (!(c->fixed[node] & (1u << d)))
			idx[m++] = d;
	return m;
}

int eng_chain_order(const eng_chain *c)
{
	int n = 0, idx[ND];
	for (int j = 0; j < c->nn; j++)
		if (c->master[j])
			n += free_dofs(c, j, idx);
	return n;
}

int eng_chain_master_dof(const eng_chain *c, int k, int *node, int *dof)
{
	int n = 0, idx[ND];
	for (int j = 0; j < c->nn; j++) {
		if (!c->master[j])
			continue;
		int m = free_dofs(c, j, idx);
		if (k < n + m) {
			*node = j;
			*dof = idx[k - n];
			return ENG_OK;
		}
		n += m;
	}
	return ENG_EINVAL;
}

int eng_chain_pole_element(const eng_chain *c) { return c->pole_elem; }

/* ---- small dense helpers (column-major, leading dimension given) --------------------- */

/* Adds the nodal terms of node j into the nd x nd block K (ld nd). */
static int add_nodal(const eng_chain *c, int j, double omega, unsigned flags, eng_cplx *K, eng_cplx *dK)
{
	eng_cplx t[ND * ND], dt[ND * ND];
	int nd = c->nd;
	for (int i = c->nhead[j]; i >= 0; i = c->nod[i].next) {
		memset(t, 0, sizeof(eng_cplx) * (size_t)(nd * nd));
		memset(dt, 0, sizeof(eng_cplx) * (size_t)(nd * nd));
		int st = c->nod[i].fn(c->nod[i].data, omega, flags, t, dK ? dt : NULL);
		if (st)
			return st;
		/* the nodal function writes nd x nd with leading dimension nd */
		for (int r = 0; r < nd; r++)
			for (int q = 0; q < nd; q++) {
				K[r + q * ND] += t[r + q * nd];
				if (dK)
					dK[r + q * ND] += dt[r + q * nd];
			}
	}
	return ENG_OK;
}

/* Inertia of a Hermitian m x m matrix from its Bunch-Kaufman factorisation: the number of
 * negative eigenvalues. a is overwritten. Returns -1 when exactly singular, -2 on error. */
static int hermitian_negatives(int m, eng_cplx *a, int lda)
{
	if (m == 0)
		return 0;
	if (m == 1) {
		double v = creal(a[0]);
		return v < 0 ? 1 : (v > 0 ? 0 : -1);
	}
	if (m == 2) {
		/* eigenvalue signs of a 2x2 Hermitian matrix from its determinant and trace: no
		 * LAPACK call (and no BLAS thread wake-up) on the hot path of lateral chains */
		double a11 = creal(a[0]), a22 = creal(a[1 + lda]);
		double det = a11 * a22 - creal(a[1] * conj(a[1]));
		if (det < 0)
			return 1;
		if (det == 0)
			return -1;
		return a11 + a22 < 0 ? 2 : 0;
	}
	lapack_int ipiv[64];
	eng_cplx work[256];
	if (m > 64)
		return -2;
	lapack_int info = LAPACKE_zhetrf_work(LAPACK_COL_MAJOR, 'L', m, a, lda, ipiv, work, 256);
	if (info < 0)
		return -2;
	if (info > 0)
		return -1;
	int neg = 0;
	for (int k = 0; k < m;) {
		if (ipiv[k] > 0) {
			double d = creal(a[k + (size_t)k * lda]);
			if (d < 0)
				neg++;
			k++;
		} else {
			/* 2x2 block: one eigenvalue of each sign when its determinant is negative. */
			double a11 = creal(a[k + (size_t)k * lda]);
			double a22 = creal(a[k + 1 + (size_t)(k + 1) * lda]);
			eng_cplx a21 = a[k + 1 + (size_t)k * lda];
			double det = a11 * a22 - creal(a21 * conj(a21));
			if (det < 0)
				neg += 1;
			else if (a11 + a22 < 0)
				neg += 2;
			k += 2;
		}
	}
	return neg;
}

/* Solves A X = B (A: m x m general, ld ND; B: m x nrhs, ld ND) in place. A is overwritten.
 * Returns ENG_ESING when A is singular. */
static int solve_small(int m, eng_cplx *A, int nrhs, eng_cplx *B)
{
	if (m == 0 || nrhs == 0)
		return ENG_OK;
	if (m == 1) {
		if (A[0] == 0)
			return ENG_ESING;
		/* 1/a by scaling (Smith-like): no overflow, and none of C99's slow __divdc3 */
		double re = creal(A[0]), im = cimag(A[0]);
		double sc = fmax(fabs(re), fabs(im));
		re /= sc;
		im /= sc;
		double d = (re * re + im * im) * sc;
		eng_cplx inv = (re / d) - I * (im / d);
		for (int r = 0; r < nrhs; r++)
			B[(size_t)r * ND] *= inv;
		return ENG_OK;
	}
	if (m == 2) {
		/* Cramer's rule for the 2x2 pivot blocks of planar lateral chains */
		eng_cplx det = A[0] * A[1 + ND] - A[ND] * A[1];
		if (det == 0)
			return ENG_ESING;
		for (int r = 0; r < nrhs; r++) {
			eng_cplx *b = B + (size_t)r * ND;
			eng_cplx x0 = (A[1 + ND] * b[0] - A[ND] * b[1]) / det;
			eng_cplx x1 = (A[0] * b[1] - A[1] * b[0]) / det;
			b[0] = x0;
			b[1] = x1;
		}
		return ENG_OK;
	}
	lapack_int ipiv[ND];
	lapack_int info = LAPACKE_zgesv_work(LAPACK_COL_MAJOR, m, nrhs, A, ND, ipiv, B, ND);
	if (info > 0)
		return ENG_ESING;
	return info < 0 ? ENG_ELAPACK : ENG_OK;
}

/* Zeros the nd x nd block of an ND-strided matrix. */
static void zero_block(eng_cplx *A, int nd)
{
	for (int b = 0; b < nd; b++)
		memset(A + (size_t)b * ND, 0, sizeof(eng_cplx) * (size_t)nd);
}

/* Copies the nd x nd block of an ND-strided matrix. */
static void copy_block(eng_cplx *dst, const eng_cplx *src, int nd)
{
	for (int b = 0; b < nd; b++)
		memcpy(dst + (size_t)b * ND, src + (size_t)b * ND, sizeof(eng_cplx) * (size_t)nd);
}

/* Index of the first restrained-matrix dof of master node j. */
static int master_offset(const eng_chain *c, int j)
{
	int n = 0, idx[ND];
	for (int i = 0; i < j; i++)
		if (c->master[i])
			n += free_dofs(c, i, idx);
	return n;
}

/* Scatters the nd x nd block B (ld ND) at (node r, node s) of the restrained matrix. */
static void scatter(const eng_chain *c, eng_cplx *Dg, int order, int r, int s, const eng_cplx *B)
{
	int ir[ND], is[ND];
	int mr = free_dofs(c, r, ir), ms = free_dofs(c, s, is);
	int orr = master_offset(c, r), os = master_offset(c, s);
	for (int a = 0; a < mr; a++)
		for (int b = 0; b < ms; b++)
			Dg[(orr + a) + (size_t)(os + b) * order] += B[ir[a] + (size_t)is[b] * ND];
}

/* The active two-port of the condensation sweep. */
typedef struct {
	eng_cplx Q11[ND * ND], Q12[ND * ND], Q21[ND * ND], Q22[ND * ND];
	int have_left, L, poles;
} sweep_state;

/* Eliminates a slave station whose free dofs are f[0..m) (Q22 holds its condensed block
 * and nodal terms): attaches the next element E ((2nd) x (2nd); NULL at the last node),
 * counts the negative pivots (count), and updates the two-port. */
static int eliminate(const eng_chain *c, sweep_state *S, eng_cplx *Dg, int order, const eng_cplx *E,
		     const int *f, int m, int count)
{
	const int nd = c->nd, n2 = 2 * nd, last = E == NULL;
	eng_cplx A[ND * ND], Ah[ND * ND], R[ND * 2 * ND];
#define EB(r, s) (E[(r) + (size_t)(s) * n2])
	for (int a = 0; a < m; a++)
		for (int b = 0; b < m; b++)
			A[a + b * ND] = S->Q22[f[a] + f[b] * ND] + (last ? 0 : EB(f[a], f[b]));
	if (count) {
		for (int a = 0; a < m; a++)
			for (int b = 0; b < m; b++)
				Ah[a + b * ND] = A[a + b * ND];
		int neg = hermitian_negatives(m, Ah, ND);
		if (neg == -1)
			return ENG_ESING;
		if (neg < 0)
			return ENG_ELAPACK;
		S->poles += neg;
	}
	/* right-hand sides: [Q21_f (m x nd) | E12_f (m x nd)] */
	int nr = 0;
	if (S->have_left) {
		for (int b = 0; b < nd; b++)
			for (int a = 0; a < m; a++)
				R[a + (size_t)b * ND] = S->Q21[f[a] + b * ND];
		nr += nd;
	}
	if (!last) {
		for (int b = 0; b < nd; b++)
			for (int a = 0; a < m; a++)
				R[a + (size_t)(nr + b) * ND] = EB(f[a], nd + b);
		nr += nd;
	}
	int st = solve_small(m, A, nr, R);
	if (st)
		return st;
	const eng_cplx *XQ = R;                               /* A^-1 Q21_f */
	const eng_cplx *XE = R + (S->have_left ? nd * ND : 0); /* A^-1 E12_f */
	eng_cplx nQ11[ND * ND], nQ12[ND * ND], nQ21[ND * ND], nQ22[ND * ND];
	zero_block(nQ11, nd); /* written below only with a left master */
	if (S->have_left) {
		for (int a = 0; a < nd; a++)
			for (int b = 0; b < nd; b++) {
				eng_cplx s11 = 0, s12 = 0;
				for (int k = 0; k < m; k++) {
					s11 += S->Q12[a + f[k] * ND] * XQ[k + b * ND];
					if (!last)
						s12 += S->Q12[a + f[k] * ND] * XE[k + b * ND];
				}
				nQ11[a + b * ND] = S->Q11[a + b * ND] - s11;
				nQ12[a + b * ND] = -s12;
			}
	}
	if (!last) {
		for (int a = 0; a < nd; a++)
			for (int b = 0; b < nd; b++) {
				eng_cplx s21 = 0, s22 = 0;
				for (int k = 0; k < m; k++) {
					if (S->have_left)
						s21 += EB(nd + a, f[k]) * XQ[k + b * ND];
					s22 += EB(nd + a, f[k]) * XE[k + b * ND];
				}
				nQ21[a + b * ND] = -s21;
				nQ22[a + b * ND] = EB(nd + a, nd + b) - s22;
			}
	}
#undef EB
	if (S->have_left) {
		copy_block(S->Q11, nQ11, nd);
		if (!last) {
			copy_block(S->Q12, nQ12, nd);
			copy_block(S->Q21, nQ21, nd);
		}
	}
	if (!last)
		copy_block(S->Q22, nQ22, nd);
	else if (S->have_left)
		scatter(c, Dg, order, S->L, S->L, S->Q11);
	return ENG_OK;
}

/* Element j's D at omega into E, its J0 into *j0 (when count). When the element sits near
 * one of its poles and can be split, E is its upper piece instead and *split is set: the
 * caller then eliminates a virtual node and attaches the lower piece (elem_piece), which
 * is the same exact condensation without the pole in any pivot. */
static int elem_eval(eng_chain *c, int j, double omega, unsigned fl, eng_cplx *E, int *j0, int *split)
{
	const chain_elem *e = &c->el[j];
	int n2 = 2 * c->nd;
	memset(E, 0, sizeof(eng_cplx) * (size_t)(n2 * n2));
	int st = e->dsm(e->data, omega, fl, E, NULL, j0);
	*split = 0;
	if (near_pole(c, j, omega, fl & ENG_UNDAMPED, st, E)) {
		*split = 1;
		memset(E, 0, sizeof(eng_cplx) * (size_t)(n2 * n2));
		st = e->dsm(e->piece[0], omega, fl, E, NULL, j0);
	}
	if (st)
		c->pole_elem = j;
	else
		c->escale = fmax(c->escale, max_abs(E, n2 * n2));
	return st;
}

static int elem_piece(eng_chain *c, int j, double omega, unsigned fl, eng_cplx *E, int *j0)
{
	int n2 = 2 * c->nd;
	memset(E, 0, sizeof(eng_cplx) * (size_t)(n2 * n2));
	int st = c->el[j].dsm(c->el[j].piece[1], omega, fl, E, NULL, j0);
	if (st)
		c->pole_elem = j;
	else
		c->escale = fmax(c->escale, max_abs(E, n2 * n2));
	return st;
}

/* One condensation sweep. Dg: order x order (written). neg_pole: negatives of eliminated
 * pivots plus element J0 (the count of the chain with its masters clamped). */
static int sweep(eng_chain *c, double omega, unsigned flags, eng_cplx *Dg, int order, int count,
		 int *neg_pole)
{
	const int nd = c->nd, n2 = 2 * nd;
	sweep_state S;
	eng_cplx E[4 * ND * ND];
	int all[ND];
	unsigned fl = flags | (count ? ENG_WANT_J0 : 0);

	for (int d = 0; d < nd; d++)
		all[d] = d;
	S.have_left = 0;
	S.L = -1;
	S.poles = 0;
	c->escale = 0;
	memset(Dg, 0, sizeof(eng_cplx) * (size_t)order * (size_t)order);
	zero_block(S.Q22, nd);
	for (int j = 0; j < c->nn; j++) {
		int st = add_nodal(c, j, omega, flags, S.Q22, NULL);
		if (st)
			return st;
		int last = (j == c->nn - 1), split = 0;
		if (!last) {
			int j0 = 0;
			if ((st = elem_eval(c, j, omega, fl, E, count ? &j0 : NULL, &split)))
				return st;
			S.poles += j0;
		}
		if (c->master[j]) {
			if (S.have_left) {
				scatter(c, Dg, order, S.L, S.L, S.Q11);
				scatter(c, Dg, order, S.L, j, S.Q12);
				scatter(c, Dg, order, j, S.L, S.Q21);
			}
			scatter(c, Dg, order, j, j, S.Q22);
			if (!last) {
				S.have_left = 1;
				S.L = j;
				for (int a = 0; a < nd; a++)
					for (int b = 0; b < nd; b++) {
						S.Q11[a + b * ND] = E[a + (size_t)b * n2];
						S.Q12[a + b * ND] = E[a + (size_t)(nd + b) * n2];
						S.Q21[a + b * ND] = E[nd + a + (size_t)b * n2];
						S.Q22[a + b * ND] = E[nd + a + (size_t)(nd + b) * n2];
					}
			}
		} else {
			int f[ND];
			int m = free_dofs(c, j, f);
			if ((st = eliminate(c, &S, Dg, order, last ? NULL : E, f, m, count)))
				return st;
		}
		if (split) {
			/* the virtual node inside element j: all dofs free, no nodal terms */
			int j0 = 0;
			if ((st = elem_piece(c, j, omega, fl, E, count ? &j0 : NULL)))
				return st;
			S.poles += j0;
			if ((st = eliminate(c, &S, Dg, order, E, all, nd, count)))
				return st;
		}
	}
	if (neg_pole)
		*neg_pole = S.poles;
	return ENG_OK;
}

/* Restrained matrix with both parts of the count: the pole count P (masters clamped) and
 * the negatives of Dg. */
static int restrained2(eng_chain *c, double omega, unsigned flags, eng_cplx *Dg, int *pole, int *dgneg,
		       int rigid)
{
	int order = eng_chain_order(c);
	int count = pole || dgneg;
	int p = 0;
	c->pole_elem = -1;
	int st = sweep(c, omega, flags, Dg, order, count, &p);
	if (st)
		return st;
	if (pole)
		*pole = p;
	if (dgneg) {
		eng_cplx small[16 * 16];
		eng_cplx *tmp = order <= 16 ? small : malloc(sizeof(eng_cplx) * (size_t)order * order);
		if (!tmp)
			return ENG_ENOMEM;
		memcpy(tmp, Dg, sizeof(eng_cplx) * (size_t)order * order);
		int neg = order == 0 ? 0 : (order > 64 || rigid ? -2 : hermitian_negatives(order, tmp, order));
		if (neg == -2) {
			/* large restrained matrices: inertia from the eigenvalues */
			memcpy(tmp, Dg, sizeof(eng_cplx) * (size_t)order * order);
			double *w = malloc(sizeof(double) * (size_t)order);
			if (!w) {
				free(tmp);
				return ENG_ENOMEM;
			}
			lapack_int info = LAPACKE_zheev(LAPACK_COL_MAJOR, 'N', 'L', order, tmp, order, w);
			/* rigid: an eigenvalue round-off cannot tell from zero is a rigid-body
			 * mode at omega ~ 0, whose eigenvalue -omega^2 M is negative */
			double thr = rigid ? RIGID_TOL * c->escale : 0;
			neg = 0;
			for (int i = 0; i < order; i++)
				if (w[i] < thr)
					neg++;
			free(w);
			if (info) {
				if (tmp != small)
					free(tmp);
				return ENG_ELAPACK;
			}
		}
		if (tmp != small)
			free(tmp);
		if (neg == -1)
			return ENG_ESING;
		*dgneg = neg;
	}
	return ENG_OK;
}

int eng_chain_restrained(eng_chain *c, double omega, unsigned flags, eng_cplx *Dg, int *count)
{
	if (!isfinite(omega) || !Dg)
		return ENG_EINVAL;
	if (count && !(flags & ENG_UNDAMPED))
		return ENG_EINVAL;
	int p = 0, s = 0;
	int st = restrained2(c, omega, flags, Dg, count ? &p : NULL, count ? &s : NULL, 0);
	if (!st && count)
		*count = p + s;
	return st;
}

static int ensure_dg(eng_chain *c, int order)
{
	if (c->dg && order * order <= c->dg_cap)
		return ENG_OK;
	eng_cplx *p = realloc(c->dg, sizeof(eng_cplx) * (size_t)(order * order + 1));
	if (!p)
		return ENG_ENOMEM;
	c->dg = p;
	c->dg_cap = order * order;
	return ENG_OK;
}

/* Count at omega, moving omega off an exact pole by a few ulps-worth of relative steps. */
static int count_split(eng_chain *c, double *omega, int *pole, int *dgneg)
{
	int st = ensure_dg(c, eng_chain_order(c));
	if (st)
		return st;
	double w = *omega;
	if (w <= c->rigid_floor) {
		/* the floor of a root search: an eigenvalue round-off cannot tell from zero is a
		 * rigid-body mode (below it), whatever sign the rounding gave it */
		st = restrained2(c, w, ENG_UNDAMPED, c->dg, pole, dgneg, 1);
		if (st != ENG_ESING)
			return st;
	}
	/* An exact zero pivot (w on a pole, or a rigid-body mode whose -w^2 M is below the
	 * round-off of K): step w up by 1e-14 growing fourfold to at most 2e-7 relative. A
	 * count is wanted at a bracket end, and the caller takes the moved end. */
	for (int k = 0; k < 14; k++) {
		st = restrained2(c, w, ENG_UNDAMPED, c->dg, pole, dgneg, 0);
		if (st != ENG_ESING)
			break;
		w = *omega * (1 + 1e-14 * pow(4.0, k)) + (*omega == 0 ? 1e-300 : 0);
	}
	/* A restrained matrix that stays exactly singular however omega moves is a rigid-body
	 * mode far below omega's round-off (-omega^2 M below eps K): it counts as below. */
	if (st == ENG_ESING) {
		w = *omega;
		st = restrained2(c, w, ENG_UNDAMPED, c->dg, pole, dgneg, 1);
	}
	*omega = w;
	return st;
}

int eng_chain_count(eng_chain *c, double omega, int *count)
{
	int p, s;
	double w = omega;
	int st = count_split(c, &w, &p, &s);
	if (!st)
		*count = p + s;
	return st;
}

/* The i-th smallest eigenvalue (0-based) of the restrained matrix at omega. */
static int dg_eigenvalue(eng_chain *c, double omega, int i, double *lambda)
{
	int order = eng_chain_order(c);
	int st = ensure_dg(c, order);
	if (st)
		return st;
	/* an exact zero pivot of the condensation inside the bracket (a sub-chain's own
	 * frequency, hit to the last bit by commensurate pieces): the eigenvalue is continuous
	 * there, so a step of a few ulps of omega reads it */
	for (int k = 0; k < 6; k++) {
		st = restrained2(c, omega * (1 + (k ? 1e-15 * pow(4.0, k) : 0)), ENG_UNDAMPED, c->dg, NULL, NULL, 0);
		if (st != ENG_ESING)
			break;
	}
	if (st)
		return st;
	if (order == 1) {
		*lambda = creal(c->dg[0]);
		return ENG_OK;
	}
	double w[64];
	double *wp = order <= 64 ? w : malloc(sizeof(double) * (size_t)order);
	if (!wp)
		return ENG_ENOMEM;
	lapack_int info = LAPACKE_zheev(LAPACK_COL_MAJOR, 'N', 'L', order, c->dg, order, wp);
	if (!info)
		*lambda = wp[i];
	if (wp != w)
		free(wp);
	return info ? ENG_ELAPACK : ENG_OK;
}

/* Refines the root in [lo, hi] where J(lo) = jlo < k <= J(hi).
 * Strategy: bisect on the count until the bracket holds no pole of the condensation
 * (the clamped-masters count is equal at both ends) and the restrained matrix accounts for
 * the jump; then a safeguarded secant (Illinois) on its eigenvalue crossing zero, which is
 * continuous and decreasing there. Falls back to bisection of the count. */
static int refine_root(eng_chain *c, int k, double lo, double hi, double rtol, const eng_control *ctl,
		       double *root)
{
	int plo, slo, phi, shi, st;
	double a = lo, b = hi;
	if ((st = count_split(c, &a, &plo, &slo)) || (st = count_split(c, &b, &phi, &shi)))
		return st;
	for (int it = 0; it < ENG_IDSM_MAX_ROOT_ITER; it++) {
		if ((st = eng_control_check(ctl)))
			return st;
		if (b - a <= rtol * b) {
			*root = 0.5 * (a + b);
			return ENG_OK;
		}
		if (plo == phi && shi > slo) {
			/* index of the eigenvalue whose crossing is the k-th root */
			int idx = slo + (k - (plo + slo)) - 1;
			double fa, fb;
			if ((st = dg_eigenvalue(c, a, idx, &fa)) || (st = dg_eigenvalue(c, b, idx, &fb)))
				goto bisect;
			if (!(fa > 0 && fb <= 0))
				goto bisect;
			int side = 0;
			for (int s = 0; s < ENG_IDSM_MAX_ROOT_ITER; s++) {
				if ((st = eng_control_check(ctl)))
					return st;
				if (b - a <= rtol * b || fb == 0) {
					*root = fb == 0 ? b : 0.5 * (a + b);
					return ENG_OK;
				}
				double m = (a * fb - b * fa) / (fb - fa);
				if (!(m > a && m < b))
					m = 0.5 * (a + b);
				/* keep the new point off the bracket ends so the bracket shrinks */
				double guard = 0.25 * rtol * b;
				if (m - a < guard)
					m = a + guard;
				if (b - m < guard)
					m = b - guard;
				double fm;
				st = dg_eigenvalue(c, m, idx, &fm);
				if (st == ENG_ESING) {
					m = 0.5 * (a + b);
					st = dg_eigenvalue(c, m, idx, &fm);
				}
				if (st == ENG_ESING)
					goto bisect; /* the count still brackets the root */
				if (st)
					return st;
				if (fm > 0) {
					a = m;
					fa = fm;
					if (side == -1)
						fb *= 0.5;
					side = -1;
				} else {
					b = m;
					fb = fm;
					if (side == 1)
						fa *= 0.5;
					side = 1;
				}
			}
			return ENG_EMAXITER;
		}
	bisect:;
		double m = 0.5 * (a + b);
		int pm, sm;
		if ((st = count_split(c, &m, &pm, &sm)))
			return st;
		if (pm + sm < k) {
			a = m;
			plo = pm;
			slo = sm;
		} else {
			b = m;
			phi = pm;
			shi = sm;
		}
	}
	return ENG_EMAXITER;
}

int eng_chain_roots(eng_chain *c, double omega_max, int nmax, double rtol, const eng_control *ctl,
		    double *roots, int *nroots, int *count_below)
{
	int st = ENG_OK, J;
	double *lo = NULL, *hi = NULL;
	if (nmax < 1 || !roots || !nroots || !isfinite(omega_max))
		return ENG_EINVAL;
	if (rtol <= 0)
		rtol = 1e-10;
	*nroots = 0;
	double top = omega_max;
	if (top > 0) {
		if ((st = eng_chain_count(c, top, &J)))
			return st;
	} else {
		top = 1.0;
		for (int i = 0;; i++) {
			if ((st = eng_chain_count(c, top, &J)))
				return st;
			if (J >= nmax)
				break;
			if (i == ENG_IDSM_MAX_BRACKET_DOUBLINGS || top > ENG_IDSM_OMEGA_CEILING)
				return ENG_ERANGE;
			top *= 2;
		}
	}
	if (count_below)
		*count_below = J;
	int n = J < nmax ? J : nmax;
	if (n == 0)
		return ENG_OK;
	/* zero-frequency (rigid-body) modes: those counted below a tiny fraction of the band */
	double floor_w = top * RIGID_FRACTION;
	int z;
	c->rigid_floor = floor_w;
	if ((st = eng_chain_count(c, floor_w, &z)))
		goto out;
	lo = malloc(sizeof(double) * (size_t)n);
	hi = malloc(sizeof(double) * (size_t)n);
	if (!lo || !hi) {
		st = ENG_ENOMEM;
		goto out;
	}
	for (int k = 0; k < n; k++) {
		lo[k] = floor_w;
		hi[k] = top;
	}
	for (int k = 0; k < n && k < z; k++)
		roots[k] = 0;
	for (int k = z; k < n; k++) {
		/* narrow every remaining bracket with the counts already known (multi-root WW) */
		while (hi[k] - lo[k] > 0.05 * hi[k]) {
			if ((st = eng_control_check(ctl)))
				goto out;
			double m = 0.5 * (lo[k] + hi[k]);
			int jm;
			if ((st = eng_chain_count(c, m, &jm)))
				goto out;
			for (int q = k; q < n; q++) {
				if (jm >= q + 1 && m < hi[q])
					hi[q] = m;
				if (jm < q + 1 && m > lo[q])
					lo[q] = m;
			}
		}
		if ((st = refine_root(c, k + 1, lo[k], hi[k], rtol, ctl, &roots[k])))
			goto out;
		for (int q = k + 1; q < n; q++)
			if (lo[q] < roots[k] * (1 - rtol))
				lo[q] = roots[k] * (1 - rtol);
		eng_control_progress(ctl, (double)(k + 1) / (double)n);
	}
	/* A rigid-body mode sits at zero, where the count is decided by round-off (the pivots
	 * are -w^2 M against eps K): a root below RIGID_FRACTION of the band is that mode. */
	for (int k = 0; k < n; k++)
		if (roots[k] < RIGID_FRACTION * top * (1 + 1e-6))
			roots[k] = 0;
	/* a multiple root is found once per multiplicity: keep them ordered */
	for (int k = 1; k < n; k++)
		if (roots[k] < roots[k - 1])
			roots[k] = roots[k - 1];
out:
	c->rigid_floor = 0;
	if (!st)
		*nroots = n;
	free(lo);
	free(hi);
	return st;
}

/* ---- full nodal system: banded assembly, solve, mode recovery ------------------------ */

/* The free dofs of the nodal system in a complex band matrix (band.h); map takes a chain dof
 * (node * nd + d) to its row, -1 for a held one. */
typedef struct {
	int n;
	int *map; /* nn*nd: free dof index or -1 */
	eng_zband z;
} band;

static void band_free(band *b)
{
	free(b->map);
	b->map = NULL;
	eng_zband_free(&b->z);
}

static int band_alloc(const eng_chain *c, band *b)
{
	memset(b, 0, sizeof *b);
	int nd = c->nd, tot = c->nn * nd;
	b->map = malloc(sizeof(int) * (size_t)tot);
	if (!b->map)
		return ENG_ENOMEM;
	int n = 0;
	for (int j = 0; j < c->nn; j++)
		for (int d = 0; d < nd; d++)
			b->map[j * nd + d] = (c->fixed[j] & (1u << d)) ? -1 : n++;
	b->n = n;
	int st = eng_zband_alloc(&b->z, n, 2 * nd - 1, 2 * nd - 1);
	if (st)
		band_free(b);
	return st;
}

/* Adds v at chain dofs (gi, gj); nothing for a held dof. Two dofs of one element lie within
 * 2 nd - 1 of each other, inside the band: eng_zband_add cannot refuse. */
static void band_add(band *b, int gi, int gj, eng_cplx v)
{
	int i = b->map[gi], j = b->map[gj];
	if (i < 0 || j < 0)
		return;
	(void)eng_zband_add(&b->z, i, j, v);
}

/* Assembles the full nodal dynamic stiffness (and, when mass != NULL, -dD/d(omega) summed
 * as a quadratic form later: not stored here). */
static int band_assemble(eng_chain *c, band *b, double omega, unsigned flags)
{
	int nd = c->nd, n2 = 2 * nd;
	eng_cplx E[4 * ND * ND], K[ND * ND];
	c->pole_elem = -1;
	for (int j = 0; j + 1 < c->nn; j++) {
		memset(E, 0, sizeof(eng_cplx) * (size_t)n2 * n2);
		int st = c->el[j].dsm(c->el[j].data, omega, flags, E, NULL, NULL);
		if (st) {
			c->pole_elem = j;
			return st;
		}
		for (int r = 0; r < n2; r++)
			for (int s = 0; s < n2; s++)
				band_add(b, j * nd + r, j * nd + s, E[r + s * n2]);
	}
	for (int j = 0; j < c->nn; j++) {
		memset(K, 0, sizeof K);
		int st = add_nodal(c, j, omega, flags, K, NULL);
		if (st)
			return st;
		for (int r = 0; r < nd; r++)
			for (int s = 0; s < nd; s++)
				band_add(b, j * nd + r, j * nd + s, K[r + s * ND]);
	}
	return ENG_OK;
}

int eng_chain_solve(eng_chain *c, double omega, unsigned flags, const eng_cplx *f, eng_cplx *u)
{
	band b;
	int st = band_alloc(c, &b);
	if (st)
		return st;
	int tot = c->nn * c->nd;
	eng_cplx *rhs = malloc(sizeof(eng_cplx) * (size_t)(b.n ? b.n : 1));
	if (!rhs) {
		st = ENG_ENOMEM;
		goto out;
	}
	if ((st = band_assemble(c, &b, omega, flags)))
		goto out;
	for (int g = 0; g < tot; g++)
		if (b.map[g] >= 0)
			rhs[b.map[g]] = f[g];
	if ((st = eng_zband_solve(&b.z, rhs)))
		goto out;
	for (int g = 0; g < tot; g++)
		u[g] = b.map[g] >= 0 ? rhs[b.map[g]] : 0;
out:
	free(rhs);
	band_free(&b);
	return st;
}

/* u^H (-dD/d(omega^2)) u over all elements and nodal terms (eq. 2.14a, 2.14b). */
static int modal_mass(eng_chain *c, double omega, const eng_cplx *u, double *mass)
{
	int nd = c->nd, n2 = 2 * nd;
	eng_cplx E[4 * ND * ND], dE[4 * ND * ND], K[ND * ND], dK[ND * ND];
	/* -dD/d(w^2) = -(dD/dw) / (2w); at w = 0 the limit is taken at a tiny w */
	double w = omega > 0 ? omega : 1e-6;
	eng_cplx q = 0;
	for (int j = 0; j + 1 < c->nn; j++) {
		memset(dE, 0, sizeof(eng_cplx) * (size_t)n2 * n2);
		int st = c->el[j].dsm(c->el[j].data, w, ENG_UNDAMPED, E, dE, NULL);
		if (st)
			return st;
		const eng_cplx *ue = u + (size_t)j * nd;
		for (int r = 0; r < n2; r++)
			for (int s = 0; s < n2; s++)
				q += conj(ue[r]) * dE[r + s * n2] * ue[s];
	}
	for (int j = 0; j < c->nn; j++) {
		memset(K, 0, sizeof K);
		memset(dK, 0, sizeof dK);
		int st = add_nodal(c, j, w, ENG_UNDAMPED, K, dK);
		if (st)
			return st;
		const eng_cplx *un = u + (size_t)j * nd;
		for (int r = 0; r < nd; r++)
			for (int s = 0; s < nd; s++)
				q += conj(un[r]) * dK[r + s * ND] * un[s];
	}
	*mass = -creal(q) / (2 * w);
	return ENG_OK;
}

int eng_chain_mode(eng_chain *c, double omega, int dof_norm, eng_cplx *u, double *mass)
{
	band b;
	int st = band_alloc(c, &b);
	if (st)
		return st;
	int tot = c->nn * c->nd;
	eng_cplx *x = malloc(sizeof(eng_cplx) * (size_t)(b.n ? b.n : 1));
	if (!x) {
		st = ENG_ENOMEM;
		goto out;
	}
	/* An element on (or within ~1e-6 of) its own clamped-clamped frequency has a D of size
	 * 1/distance: the LU below would lose the mode (and a mode with nodes at both of its
	 * ends has no nodal motion at all). Report it: eng_chain_mode_rebuild splits it. */
	c->pole_elem = -1;
	for (int j = 0; j + 1 < c->nn; j++) {
		eng_cplx E[4 * ND * ND];
		int n2 = 2 * c->nd;
		memset(E, 0, sizeof(eng_cplx) * (size_t)(n2 * n2));
		int sd = c->el[j].dsm(c->el[j].data, omega, ENG_UNDAMPED, E, NULL, NULL);
		if (near_pole(c, j, omega, ENG_UNDAMPED, sd, E)) {
			c->pole_elem = j;
			st = ENG_ESING;
			goto out;
		}
	}
	if (b.n == 0) {
		st = ENG_EINVAL;
		goto out;
	}
	/* Inverse iteration at the root: the LU of a nearly singular banded matrix; an exactly
	 * zero pivot is moved off by a relative shift of the frequency. */
	double w = omega;
	for (int k = 0; k < 6; k++) {
		eng_zband_zero(&b.z);
		if ((st = band_assemble(c, &b, w, ENG_UNDAMPED)))
			goto out;
		st = eng_zband_lu(&b.z);
		if (st != ENG_ESING)
			break;
		/* a zero (rigid-body) root has no relative scale: grow an absolute shift; the
		 * shape error is of order w^2 M / K, far below what is reported */
		w = omega > 0 ? omega * (1 + 1e-13 * (double)(1 << (2 * k))) : 1e-9 * pow(100.0, k);
	}
	if (st == ENG_ESING) {
		/* still an exact zero pivot (a root whose last pivot cancels to 0.0, a soft
		 * spring against stiff pipe): inverse iteration's classical remedy, the zero
		 * pivot of U replaced by eps times the matrix scale; the solve then returns the
		 * null vector amplified */
		const eng_zband *z = &b.z;
		double sc = 0;
		for (size_t q = 0; q < (size_t)z->ldab * (size_t)z->n; q++)
			sc = fmax(sc, cabs(z->ab[q]));
		for (int i = 0; i < z->n; i++) {
			eng_cplx *d = &z->ab[(size_t)(z->kl + z->ku) + (size_t)i * z->ldab];
			if (*d == 0)
				*d = DBL_EPSILON * (sc > 0 ? sc : 1.0);
		}
		st = ENG_OK;
	}
	if (st)
		goto out;
	for (int i = 0; i < b.n; i++)
		x[i] = 1.0 + 0.5 * cos(1.2345 * i + 0.3);
	for (int it = 0; it < 3; it++) {
		if ((st = eng_zband_lu_solve(&b.z, x)))
			goto out;
		double nrm = 0;
		for (int i = 0; i < b.n; i++)
			nrm = fmax(nrm, cabs(x[i]));
		if (!(nrm > 0) || !isfinite(nrm)) {
			st = ENG_ESING;
			goto out;
		}
		for (int i = 0; i < b.n; i++)
			x[i] /= nrm;
	}
	for (int g = 0; g < tot; g++)
		u[g] = b.map[g] >= 0 ? x[b.map[g]] : 0;
	/* normalise: largest |u| of dof_norm is 1, real positive */
	int gmax = -1;
	double amax = 0;
	for (int j = 0; j < c->nn; j++) {
		int g = j * c->nd + (dof_norm >= 0 && dof_norm < c->nd ? dof_norm : 0);
		if (cabs(u[g]) > amax) {
			amax = cabs(u[g]);
			gmax = g;
		}
	}
	if (gmax < 0) {
		for (int g = 0; g < tot; g++)
			if (cabs(u[g]) > amax) {
				amax = cabs(u[g]);
				gmax = g;
			}
	}
	eng_cplx scale = conj(u[gmax]) / (amax * amax);
	for (int g = 0; g < tot; g++)
		u[g] *= scale;
	if (mass)
		st = modal_mass(c, omega, u, mass);
out:
	free(x);
	band_free(&b);
	return st;
}

int eng_chain_shape_at(const eng_chain *c, double omega, unsigned flags, const eng_cplx *u, double x,
		       int dof, eng_cplx *value)
{
	int nd = c->nd;
	if (dof < 0 || dof >= nd || !isfinite(x))
		return ENG_EINVAL;
	double len = c->x[c->nn - 1] - c->x[0];
	double tol = 1e-12 * fmax(1.0, fabs(len));
	for (int j = 0; j < c->nn; j++)
		if (fabs(c->x[j] - x) <= tol) {
			*value = u[(size_t)j * nd + dof];
			return ENG_OK;
		}
	for (int j = 0; j + 1 < c->nn; j++) {
		if (x > c->x[j] && x < c->x[j + 1]) {
			if (!c->el[j].shape)
				return ENG_EINVAL;
			eng_cplx out[ND];
			int st = c->el[j].shape(c->el[j].data, omega, flags, x - c->x[j], u + (size_t)j * nd, out);
			if (st)
				return st;
			*value = out[dof];
			return ENG_OK;
		}
	}
	return ENG_EINVAL;
}

int eng_chain_mode_rebuild(eng_chain_builder build, void *ctx, double *extra, int nextra, int max_splits,
			   double omega, int dof_norm, eng_chain **chain, eng_cplx **u, double *modal_mass)
{
	int st = ENG_OK;
	eng_chain *ch = NULL;
	eng_cplx *x = NULL;
	*chain = NULL;
	*u = NULL;
	for (int attempt = 0;; attempt++) {
		eng_chain_free(ch);
		ch = NULL;
		free(x);
		x = NULL;
		if ((st = build(ctx, extra, nextra, &ch)))
			goto out;
		x = malloc(sizeof(eng_cplx) * (size_t)ch->nn * (size_t)ch->nd);
		if (!x) {
			st = ENG_ENOMEM;
			goto out;
		}
		st = eng_chain_mode(ch, omega, dof_norm, x, modal_mass);
		if (st != ENG_ESING || attempt == max_splits)
			break;
		int e = eng_chain_pole_element(ch);
		if (e < 0)
			break;
		double a = ch->x[e], b = ch->x[e + 1];
		extra[nextra++] = a + 0.3819660112501051 * (b - a); /* golden split: no new pole */
	}
	if (st)
		goto out;
	*chain = ch;
	*u = x;
	ch = NULL;
	x = NULL;
out:
	eng_chain_free(ch);
	free(x);
	return st;
}

/* |field| at x inside element j (local coordinate s). */
static int elem_abs(const eng_chain *c, int j, double omega, unsigned flags, const eng_cplx *u, int dof, double s,
		    eng_cplx *v)
{
	eng_cplx out[ND];
	int st = c->el[j].shape(c->el[j].data, omega, flags, s, u + (size_t)j * c->nd, out);
	if (!st)
		*v = out[dof];
	return st;
}

/* Golden-section search of the largest |v| of element j on [a, b] (local coordinates), from
 * the start point xs (value vs): the best point found into *xs, *vs. */
static int golden_peak(const eng_chain *c, int j, double omega, unsigned flags, const eng_cplx *u, int dof, double a,
		       double b, double *xs, eng_cplx *vs)
{
	int st;
	double len = c->x[j + 1] - c->x[j];
	double x1 = b - (1 - GOLDEN_T) * (b - a), x2 = a + (1 - GOLDEN_T) * (b - a);
	eng_cplx v1, v2;
	if ((st = elem_abs(c, j, omega, flags, u, dof, x1, &v1)) || (st = elem_abs(c, j, omega, flags, u, dof, x2, &v2)))
		return st;
	for (int it = 0; it < SHAPE_GOLDEN_ITER && b - a > 1e-9 * len; it++) {
		if (cabs(v1) >= cabs(v2)) {
			b = x2;
			x2 = x1;
			v2 = v1;
			x1 = b - (1 - GOLDEN_T) * (b - a);
			if ((st = elem_abs(c, j, omega, flags, u, dof, x1, &v1)))
				return st;
		} else {
			a = x1;
			x1 = x2;
			v1 = v2;
			x2 = a + (1 - GOLDEN_T) * (b - a);
			if ((st = elem_abs(c, j, omega, flags, u, dof, x2, &v2)))
				return st;
		}
	}
	if (cabs(v1) > cabs(*vs)) {
		*vs = v1;
		*xs = x1;
	}
	if (cabs(v2) > cabs(*vs)) {
		*vs = v2;
		*xs = x2;
	}
	return ENG_OK;
}

/* Scan points of element j at omega: SHAPE_SCAN per half wave (its J0 + 1). */
static int scan_points(const eng_chain *c, int j, double omega)
{
	int j0 = 0, n2 = 2 * c->nd;
	eng_cplx E[4 * ND * ND];
	memset(E, 0, sizeof(eng_cplx) * (size_t)(n2 * n2));
	if (c->el[j].dsm(c->el[j].data, omega, ENG_UNDAMPED | ENG_WANT_J0, E, NULL, &j0))
		j0 = 0;
	int ns = SHAPE_SCAN * (j0 + 1);
	return ns > SHAPE_SCAN_MAX ? SHAPE_SCAN_MAX : ns;
}

int eng_chain_shape_peak(const eng_chain *c, double omega, unsigned flags, const eng_cplx *u, int dof,
			 double *x_peak, eng_cplx *value)
{
	int st = ENG_OK, nd = c->nd;
	if (dof < 0 || dof >= nd || !u || !x_peak || !value)
		return ENG_EINVAL;
	double best = -1;
	for (int j = 0; j < c->nn; j++)
		if (cabs(u[(size_t)j * nd + dof]) > best) {
			best = cabs(u[(size_t)j * nd + dof]);
			*x_peak = c->x[j];
			*value = u[(size_t)j * nd + dof];
		}
	/* every sampled local maximum within the scan's resolution of the largest sample so far
	 * (8 points per half wave see at least cos(pi/16) > 0.98 of a peak) is refined: the
	 * true peak is never lost to a neighbour's sample, and one pass suffices since the
	 * running best never exceeds the final one */
	double sbest = best;
	double *av = malloc(sizeof(double) * (SHAPE_SCAN_MAX + 1));
	if (!av)
		return ENG_ENOMEM;
	for (int j = 0; j + 1 < c->nn; j++) {
			double len = c->x[j + 1] - c->x[j];
			if (!c->el[j].shape || !(len > 0))
				continue;
			int ns = scan_points(c, j, omega);
			av[0] = cabs(u[(size_t)j * nd + dof]);
			av[ns] = cabs(u[(size_t)(j + 1) * nd + dof]);
			for (int i = 1; i < ns; i++) {
				eng_cplx v;
				if ((st = elem_abs(c, j, omega, flags, u, dof, len * i / ns, &v)))
					goto out;
				av[i] = cabs(v);
				sbest = fmax(sbest, av[i]);
			}
			/* every sampled local maximum (the element's ends included: a peak may sit
			 * between a node and its first sample) near the best is refined */
			for (int i = 0; i <= ns; i++) {
				double l = i > 0 ? av[i - 1] : -1, r = i < ns ? av[i + 1] : -1;
				if (!(av[i] >= l && av[i] >= r && av[i] >= 0.975 * sbest && av[i] > 0))
					continue;
				double xs = len * i / ns;
				eng_cplx vs;
				if (i == 0 || i == ns)
					vs = u[(size_t)(j + (i == ns)) * nd + dof];
				else if ((st = elem_abs(c, j, omega, flags, u, dof, xs, &vs)))
					goto out;
				if ((st = golden_peak(c, j, omega, flags, u, dof, len * (i > 0 ? i - 1 : 0) / ns,
						      len * (i < ns ? i + 1 : ns) / ns, &xs, &vs)))
					goto out;
				if (cabs(vs) > best) {
					best = cabs(vs);
					*x_peak = c->x[j] + xs;
					*value = vs;
				}
			}
		}
	if (!(best > 0))
		st = ENG_EINVAL;
out:
	free(av);
	return st;
}
