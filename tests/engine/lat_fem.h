/* tests/engine/lat_fem.h: an independent fine-mesh Timoshenko beam FEM for the lateral tests
 * (test_lateral, test_gyro, test_buckling): linear w and psi with one-point (reduced)
 * integration of shear and bending (free of shear locking), consistent mass, geometric
 * stiffness -P int w'^2, the curvature and gyroscopic terms of engine/lateral.h, assembled
 * dense. Converges as h^2; the tests use Richardson extrapolation on two meshes. */
#ifndef LAT_FEM_H
#define LAT_FEM_H
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
	double L, ei, ks, mass, rot, spin, P, kap; /* kap = 1/R; ks INFINITY not allowed */
	int whirl;
} fem_beam;

/* Element matrices over [w1 psi1 w2 psi2] of length h: K (stiffness incl. -P geometric),
 * Kg (d K / dP = -int w'^2 consistent), Mw (translational mass per unit m~), Mr (rotary). */
static inline void fem_elem(const fem_beam *b, double h, double *K, double *Kg, double *Mw, double *Mr)
{
	double k2 = b->kap * b->kap;
	double gs[4] = {-1 / h, -0.5, 1 / h, -0.5};	    /* w' - psi at the midpoint */
	double gb[4] = {0.5 * k2, -1 / h, 0.5 * k2, 1 / h}; /* psi' + w/R^2 at the midpoint */
	double gw[4] = {-1 / h, 0, 1 / h, 0};		    /* w' */
	for (int i = 0; i < 4; i++)
		for (int j = 0; j < 4; j++) {
			Kg[i + 4 * j] = -h * gw[i] * gw[j];
			K[i + 4 * j] =
			    b->ks * h * gs[i] * gs[j] + b->ei * h * gb[i] * gb[j] + b->P * Kg[i + 4 * j];
			Mw[i + 4 * j] = 0;
			Mr[i + 4 * j] = 0;
		}
	/* consistent linear mass h/6 [2 1; 1 2] on w and on psi; P w^2/R^2 term */
	int wi[2] = {0, 2}, pi_[2] = {1, 3};
	for (int a = 0; a < 2; a++)
		for (int c = 0; c < 2; c++) {
			double v = h / 6.0 * (a == c ? 2.0 : 1.0);
			Mw[wi[a] + 4 * wi[c]] = v;
			Mr[pi_[a] + 4 * pi_[c]] = v;
			K[wi[a] + 4 * wi[c]] += b->P * k2 * v;
			Kg[wi[a] + 4 * wi[c]] += k2 * v;
		}
}

/* Dense global matrices of n elements: A = K - Omega^2 m~ Mw - r2 Mr (dynamic) at whirl
 * frequency om (>0, direction from b->whirl), and G = Kg; order 2(n+1), column-major. */
static inline void fem_assemble(const fem_beam *b, int n, double om, double *A, double *G)
{
	int N = 2 * (n + 1);
	double h = b->L / n, K[16], Kg[16], Mw[16], Mr[16];
	double os = b->whirl < 0 ? -om : om;
	double mt = b->mass - 2.0 * b->rot * b->kap * b->kap;
	double r2 = b->rot * (os * os - 2.0 * b->spin * os);
	memset(A, 0, sizeof(double) * N * N);
	if (G)
		memset(G, 0, sizeof(double) * N * N);
	fem_elem(b, h, K, Kg, Mw, Mr);
	for (int e = 0; e < n; e++)
		for (int j = 0; j < 4; j++)
			for (int i = 0; i < 4; i++) {
				int gi = 2 * e + i, gj = 2 * e + j;
				A[gi + N * gj] +=
				    K[i + 4 * j] - os * os * mt * Mw[i + 4 * j] - r2 * Mr[i + 4 * j];
				if (G)
					G[gi + N * gj] += Kg[i + 4 * j];
			}
}

/* Dynamic stiffness condensed to the end dofs [w1 psi1 w2 psi2] of an n-element mesh. */
static inline int fem_end_dsm(const fem_beam *b, int n, double om, double *D)
{
	int N = 2 * (n + 1), ni = N - 4;
	double *A = malloc(sizeof(double) * N * N);
	double *Aii = malloc(sizeof(double) * ni * ni), *Aib = malloc(sizeof(double) * ni * 4);
	lapack_int *ipiv = malloc(sizeof(lapack_int) * ni);
	int ends[4] = {0, 1, N - 2, N - 1}, st = -1;
	if (!A || !Aii || !Aib || !ipiv)
		goto out;
	fem_assemble(b, n, om, A, NULL);
	for (int j = 0; j < ni; j++)
		for (int i = 0; i < ni; i++)
			Aii[i + ni * j] = A[(i + 2) + N * (j + 2)];
	for (int j = 0; j < 4; j++)
		for (int i = 0; i < ni; i++)
			Aib[i + ni * j] = A[(i + 2) + N * ends[j]];
	if (LAPACKE_dgesv(LAPACK_COL_MAJOR, ni, 4, Aii, ni, ipiv, Aib, ni))
		goto out;
	for (int j = 0; j < 4; j++)
		for (int i = 0; i < 4; i++) {
			double s = A[ends[i] + N * ends[j]];
			for (int k = 0; k < ni; k++)
				s -= A[ends[i] + N * (k + 2)] * Aib[k + ni * j];
			D[i + 4 * j] = s;
		}
	st = 0;
out:
	free(A);
	free(Aii);
	free(Aib);
	free(ipiv);
	return st;
}

/* Negative eigenvalues of a dense symmetric matrix (destroys it), by Sylvester's law of
 * inertia on its Bunch-Kaufman factorisation A = L D L^T (dsytrf): D's 1x1 and 2x2 blocks. */
static inline int fem_negatives(int N, double *A)
{
	lapack_int *ip = malloc(sizeof(lapack_int) * (N ? N : 1));
	int neg = -1;
	if (ip && LAPACKE_dsytrf(LAPACK_COL_MAJOR, 'L', N, A, N, ip) >= 0) {
		neg = 0;
		for (int i = 0; i < N; i++) {
			if (ip[i] > 0 || i + 1 == N) {
				neg += A[i + N * i] < 0;
				continue;
			}
			/* 2x2 block at i, i+1 */
			double a = A[i + N * i], b = A[(i + 1) + N * i], d = A[(i + 1) + N * (i + 1)];
			double det = a * d - b * b;
			neg += det < 0 ? 1 : (a + d < 0 ? 2 : 0);
			i++;
		}
	}
	free(ip);
	return neg;
}

/* Clamped-clamped count of the mesh at om: negative eigenvalues of the interior matrix. */
static inline int fem_cc_count(const fem_beam *b, int n, double om)
{
	int N = 2 * (n + 1), ni = N - 4;
	double *A = malloc(sizeof(double) * N * N), *Ai = malloc(sizeof(double) * ni * ni);
	int neg = -1;
	if (A && Ai) {
		fem_assemble(b, n, om, A, NULL);
		for (int j = 0; j < ni; j++)
			for (int i = 0; i < ni; i++)
				Ai[i + ni * j] = A[(i + 2) + N * (j + 2)];
		neg = fem_negatives(ni, Ai);
	}
	free(A);
	free(Ai);
	return neg;
}

/* ---- A multi-segment FEM chain (top node 0 to the bit), for the BHA references ---------- */
#define FEM_MAX_SEG 16
#define FEM_MAX_SPR 16
typedef struct {
	int nseg;
	fem_beam seg[FEM_MAX_SEG];  /* seg[i].L, properties; seg[i].P ignored when distributed */
	double weight[FEM_MAX_SEG]; /* buoyed weight per length (distributed load) */
	int nel[FEM_MAX_SEG];
	int distributed; /* P(x) = wob - weight below x, else P = wob (seg P unused) */
	double wob;
	int nspr;
	double spr_at[FEM_MAX_SPR], spr_k[FEM_MAX_SPR]; /* lateral springs at nodes */
	int nmass;
	double mass_at[FEM_MAX_SPR], mass_m[FEM_MAX_SPR]; /* lumped lateral masses at nodes */
	unsigned top_fix, bit_fix;			  /* bit 0: w, bit 1: psi */
	double top_k, top_kr, bit_k, bit_mass;
} fem_chain;

static inline int fem_chain_nodes(const fem_chain *c)
{
	int n = 1;
	for (int i = 0; i < c->nseg; i++)
		n += c->nel[i];
	return n;
}

/* The mesh node at position x, or -1 when x is not a node. */
static inline int fem_node_at(const fem_chain *c, double x)
{
	double xn = 0;
	int node = 0;
	for (int i = 0; i < c->nseg; i++) {
		double h = c->seg[i].L / c->nel[i];
		for (int e = 0; e < c->nel[i]; e++) {
			xn += h;
			node++;
			if (fabs(xn - x) < 1e-6 * h)
				return node;
		}
	}
	return fabs(x) < 1e-12 ? 0 : -1;
}

/* Dense K (at the chain's loads), M (translational + rotary, non-rotating), G = dK/dwob,
 * order 2*nodes; fixed dofs are replaced by identity rows in K, zero in M and G (their
 * eigenvalues are then spurious infinities / ones: fem_chain_free_dofs lists the free ones). */
static inline void fem_chain_assemble(const fem_chain *c, double *K, double *M, double *G)
{
	int nn = fem_chain_nodes(c), N = 2 * nn;
	memset(K, 0, sizeof(double) * N * N);
	memset(M, 0, sizeof(double) * N * N);
	memset(G, 0, sizeof(double) * N * N);
	double Ltot = 0, wtot = 0;
	for (int i = 0; i < c->nseg; i++) {
		Ltot += c->seg[i].L;
		wtot += c->weight[i] * c->seg[i].L;
	}
	int e0 = 0;
	double x0 = 0, wabove = 0;
	for (int i = 0; i < c->nseg; i++) {
		fem_beam b = c->seg[i];
		double h = b.L / c->nel[i];
		for (int e = 0; e < c->nel[i]; e++) {
			double xm = (e + 0.5) * h; /* within the segment */
			double below = wtot - wabove - c->weight[i] * xm;
			b.P = c->distributed ? c->wob - below : c->wob;
			double Ke[16], Kge[16], Mw[16], Mr[16];
			fem_elem(&b, h, Ke, Kge, Mw, Mr);
			double mt = b.mass - 2 * b.rot * b.kap * b.kap;
			for (int q = 0; q < 4; q++)
				for (int p = 0; p < 4; p++) {
					int gi = 2 * (e0 + e) + p, gj = 2 * (e0 + e) + q;
					K[gi + N * gj] += Ke[p + 4 * q];
					M[gi + N * gj] += mt * Mw[p + 4 * q] + b.rot * Mr[p + 4 * q];
					G[gi + N * gj] += Kge[p + 4 * q];
				}
		}
		e0 += c->nel[i];
		x0 += b.L;
		wabove += c->weight[i] * b.L;
	}
	(void)Ltot;
	for (int s = 0; s < c->nspr; s++) {
		int node = fem_node_at(c, c->spr_at[s]);
		if (node < 0) /* a spring off the mesh: poison the model so the test fails loudly */
			K[0] = NAN;
		else if (isfinite(c->spr_k[s])) /* rigid ones are fixed dofs (fem_chain_free_dofs) */
			K[2 * node * (N + 1)] += c->spr_k[s];
	}
	for (int s = 0; s < c->nmass; s++) {
		int node = fem_node_at(c, c->mass_at[s]);
		if (node < 0)
			K[0] = NAN;
		else
			M[2 * node * (N + 1)] += c->mass_m[s];
	}
	K[0] += c->top_k;
	K[1 + N] += c->top_kr;
	K[(N - 2) * (N + 1)] += c->bit_k;
	M[(N - 2) * (N + 1)] += c->bit_mass;
}

/* The free dofs (indices) of the chain; returns their number. */
static inline int fem_chain_free_dofs(const fem_chain *c, int *idx)
{
	int N = 2 * fem_chain_nodes(c), n = 0;
	for (int g = 0; g < N; g++) {
		unsigned bit = 1u << (g % 2);
		if (g < 2 && (c->top_fix & bit))
			continue;
		if (g >= N - 2 && (c->bit_fix & bit))
			continue;
		int rigid = 0;
		for (int s = 0; s < c->nspr; s++)
			rigid |= g % 2 == 0 && isinf(c->spr_k[s]) && fem_node_at(c, c->spr_at[s]) == g / 2;
		if (!rigid)
			idx[n++] = g;
	}
	return n;
}

/* Reduced dense matrix over the free dofs: out = A(idx, idx). */
static inline void fem_reduce(int N, const double *A, int n, const int *idx, double *out)
{
	for (int j = 0; j < n; j++)
		for (int i = 0; i < n; i++)
			out[i + n * j] = A[idx[i] + N * idx[j]];
}

/* The lowest nev natural frequencies (rad/s) of the chain: K x = w^2 M x (dsygv). */
static inline int fem_chain_frequencies(const fem_chain *c, int nev, double *w)
{
	int N = 2 * fem_chain_nodes(c), st = -1;
	double *K = malloc(sizeof(double) * N * N), *M = malloc(sizeof(double) * N * N);
	double *G = malloc(sizeof(double) * N * N), *ev = malloc(sizeof(double) * N);
	int *idx = calloc((size_t)N, sizeof(int));
	double *Kr = malloc(sizeof(double) * N * N), *Mr = malloc(sizeof(double) * N * N);
	if (K && M && G && ev && idx && Kr && Mr) {
		fem_chain_assemble(c, K, M, G);
		int n = fem_chain_free_dofs(c, idx);
		fem_reduce(N, K, n, idx, Kr);
		fem_reduce(N, M, n, idx, Mr);
		if (!LAPACKE_dsygv(LAPACK_COL_MAJOR, 1, 'N', 'U', n, Kr, n, Mr, n, ev)) {
			for (int k = 0; k < nev && k < n; k++)
				w[k] = ev[k] > 0 ? sqrt(ev[k]) : -sqrt(-ev[k]);
			st = 0;
		}
	}
	free(K);
	free(M);
	free(G);
	free(ev);
	free(idx);
	free(Kr);
	free(Mr);
	return st;
}

/* Natural frequencies of the chain below w: negative eigenvalues of K - w^2 M. */
static inline int fem_chain_count(const fem_chain *c, double w)
{
	int N = 2 * fem_chain_nodes(c), neg = -1;
	double *K = malloc(sizeof(double) * N * N), *M = malloc(sizeof(double) * N * N);
	double *G = malloc(sizeof(double) * N * N), *A = malloc(sizeof(double) * N * N);
	int *idx = calloc((size_t)N, sizeof(int));
	if (K && M && G && A && idx) {
		fem_chain_assemble(c, K, M, G);
		int n = fem_chain_free_dofs(c, idx);
		for (int i = 0; i < N * N; i++)
			K[i] -= w * w * M[i];
		fem_reduce(N, K, n, idx, A);
		neg = fem_negatives(n, A);
	}
	free(K);
	free(M);
	free(G);
	free(A);
	free(idx);
	return neg;
}
#endif
