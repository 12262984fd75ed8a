/* bench/bench_lateral.c: the lateral engine against fine-mesh finite elements, both timed in
 * this run at the same accuracy: (1) a Campbell diagram, 6 whirl frequencies at 41 speeds, of
 * the Table 4.1 BHA (FEM: gyroscopic quadratic eigenproblem, state-space dgeev); (2) the first
 * 4 critical WOBs of the Table 4.5 BHA with 3 stabilizers under its own weight (FEM: geometric
 * stiffness, K0 v = WOB (-Kg) v by dsygv). The FEM (tests/engine/lat_fem.h: linear Timoshenko
 * elements, reduced integration) is refined by doubling until every value is within 1e-4 of
 * the engine's exact (rtol 1e-12) result; that mesh is timed. */
#include <lapacke.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "engine/lat_fem.h"
#include "lateral.h"

#define TARGET	  1e-4 /* accuracy both methods must reach */
#define NSPEED	  41
#define NCAMP	  6
#define RPM_MAX	  300.0 /* a drilling range */
#define NLOADS	  4
#define FEM_TIMED 3
#define DENSE_MAX_DOFS 3000 /* the dense buckling FEM is timed up to this size (minutes beyond) */ /* Campbell speeds solved by the FEM at the converged mesh (see below) */

static const eng_material steel = {210e9, 81e9, 7800, 0.3, 0.5};
static eng_section secs[5];
static eng_component comps[4];

static eng_model table41(void)
{
	static const double len[5] = {3.81, 19.812, 10.67, 10.67, 6.238};
	static const double od[5] = {0.17145, 0.17145, 0.17145, 0.2032, 0.2032};
	double at = 0;
	for (int i = 0; i < 5; i++) {
		secs[i] = (eng_section){
		    .length = len[i], .outer_diameter = od[i], .inner_diameter = 0.142876, .material = steel};
		at += len[i];
		if (i < 4)
			comps[i] = (eng_component){.type = ENG_COMP_STABILIZER, .at = at, .stiffness = 1e6};
	}
	eng_model m = {.nsections = 5, .sections = secs, .ncomponents = 4, .components = comps};
	m.top.lateral.kind = ENG_LAT_CLAMPED;
	m.bit.lateral.kind = ENG_LAT_FREE;
	return m;
}

/* Table 4.5 (sec. 4.3.3) with L3 = 47.6 m and stabilizers 2, 10 and 21 m above the bit. */
static eng_model table45(void)
{
	static const double len[3] = {47.6, 20, 10}, R[3] = {0.1016, 0.1143, 0.1397};
	static const double stab[3] = {2.0, 10.0, 21.0};
	for (int i = 0; i < 3; i++)
		secs[i] = (eng_section){.length = len[i],
					.outer_diameter = 2 * R[i],
					.inner_diameter = 2 * 0.07143,
					.material = steel};
	for (int k = 0; k < 3; k++)
		comps[k] =
		    (eng_component){.type = ENG_COMP_STABILIZER, .at = 77.6 - stab[k], .stiffness = 1e6};
	eng_model m = {.nsections = 3, .sections = secs, .ncomponents = 3, .components = comps};
	m.top.lateral.kind = ENG_LAT_CLAMPED;
	m.bit.lateral.kind = ENG_LAT_PINNED;
	return m;
}

static fem_chain to_fem(const eng_model *m, double per_m, int distributed)
{
	fem_chain c;
	memset(&c, 0, sizeof c);
	c.nseg = m->nsections;
	for (int i = 0; i < m->nsections; i++) {
		eng_beam_section p;
		eng_beam_section_props(m, &m->sections[i], ENG_STANDARD_GRAVITY, &p); /* the engine's g */
		c.seg[i] = (fem_beam){m->sections[i].length, p.ei, p.ks, p.mass, p.rot, 0, 0, 0, 1};
		c.weight[i] = p.weight;
		c.nel[i] = (int)ceil(m->sections[i].length * per_m);
	}
	c.distributed = distributed;
	for (int k = 0; k < m->ncomponents; k++) {
		c.spr_at[c.nspr] = m->components[k].at;
		c.spr_k[c.nspr++] = m->components[k].stiffness;
	}
	c.top_fix = m->top.lateral.kind == ENG_LAT_CLAMPED ? 3u : 1u;
	c.bit_fix = m->bit.lateral.kind == ENG_LAT_PINNED ? 1u : 0u;
	return c;
}

static int free_dofs(const fem_chain *c)
{
	int *idx = malloc(sizeof(int) * 2 * (size_t)fem_chain_nodes(c));
	int n = idx ? fem_chain_free_dofs(c, idx) : -1;
	free(idx);
	return n;
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return (x > y) - (x < y);
}

/* FEM whirl frequencies (Hz, the nf lowest |Omega|, both directions) at `rpm`: the complex
 * coordinate z = X + iY turns the gyroscopic FEM into (K + spin Omega G - Omega^2 M) W = 0,
 * G = 2 rho I Mr (engine/lateral.h); with V = Omega W its state-space form
 * [0 I; M^-1 K  spin M^-1 G] [W; V] = Omega [W; V] has the signed whirl frequencies as its
 * (real) eigenvalues (dgeev). Returns the seconds it took. */
static double fem_campbell_point(const fem_chain *c, double rpm, int nf, double *f_hz)
{
	double t0 = eng_now();
	int N = 2 * fem_chain_nodes(c), *idx = calloc((size_t)N, sizeof(int));
	double *K = malloc(sizeof(double) * N * N), *M = malloc(sizeof(double) * N * N);
	double *G = malloc(sizeof(double) * N * N), *Kg = malloc(sizeof(double) * N * N);
	fem_chain cr = *c;
	for (int i = 0; i < cr.nseg; i++)
		cr.seg[i].mass = 0; /* the rotary part alone */
	fem_chain_assemble(&cr, K, G, Kg);
	fem_chain_assemble(c, K, M, Kg);
	int n = fem_chain_free_dofs(c, idx), n2 = 2 * n;
	double *Mr = malloc(sizeof(double) * n * n), *Kr = malloc(sizeof(double) * n * n * 2);
	double *A = calloc((size_t)n2 * n2, sizeof(double)), *wr = malloc(sizeof(double) * n2);
	double *wi = malloc(sizeof(double) * n2);
	double spin = rpm * M_PI / 30;
	fem_reduce(N, M, n, idx, Mr);
	fem_reduce(N, K, n, idx, Kr);
	fem_reduce(N, G, n, idx, Kr + n * n);
	for (int i = 0; i < n * n; i++)
		Kr[n * n + i] *= 2 * spin;
	/* [M^-1 K, M^-1 spin G] by one Cholesky factorisation */
	int st = LAPACKE_dposv(LAPACK_COL_MAJOR, 'L', n, 2 * n, Mr, n, Kr, n);
	for (int j = 0; j < n && !st; j++) {
		A[j + n2 * (n + j)] = 1; /* top right: I */
		for (int i = 0; i < n; i++) {
			A[(n + i) + n2 * j] = Kr[i + n * j];		   /* M^-1 K */
			A[(n + i) + n2 * (n + j)] = Kr[n * n + i + n * j]; /* M^-1 spin G */
		}
	}
	if (!st)
		st = LAPACKE_dgeev(LAPACK_COL_MAJOR, 'N', 'N', n2, A, n2, wr, wi, NULL, 1, NULL, 1);
	for (int i = 0; i < n2; i++)
		wi[i] = st ? NAN : fabs(wr[i]) / (2 * M_PI);
	qsort(wi, (size_t)n2, sizeof(double), cmp_double);
	for (int k = 0; k < nf; k++)
		f_hz[k] = wi[k];
	free(idx);
	free(K);
	free(M);
	free(G);
	free(Kg);
	free(Mr);
	free(Kr);
	free(A);
	free(wr);
	free(wi);
	return eng_now() - t0;
}

/* FEM critical WOBs: K0, the stiffness at WOB 0 (the own weight puts the string in tension:
 * positive definite), and Kg = dK/dWOB give (-Kg) v = (1/WOB) K0 v (dsygv with K0 as the
 * metric; -Kg is only semi-definite); the largest 1/WOB are the lowest loads. */
static double fem_buckling(const fem_chain *c, int nl, double *P)
{
	double t0 = eng_now();
	int N = 2 * fem_chain_nodes(c), *idx = calloc((size_t)N, sizeof(int));
	double *K = malloc(sizeof(double) * N * N), *M = malloc(sizeof(double) * N * N);
	double *G = malloc(sizeof(double) * N * N), *w = malloc(sizeof(double) * N);
	fem_chain_assemble(c, K, M, G);
	int n = fem_chain_free_dofs(c, idx);
	double *A = malloc(sizeof(double) * n * n), *B = malloc(sizeof(double) * n * n);
	fem_reduce(N, G, n, idx, A);
	fem_reduce(N, K, n, idx, B);
	for (int i = 0; i < n * n; i++)
		A[i] = -A[i];
	int st = LAPACKE_dsygv(LAPACK_COL_MAJOR, 1, 'N', 'L', n, A, n, B, n, w);
	for (int k = 0; k < nl; k++)
		P[k] = st || !(w[n - 1 - k] > 0) ? NAN : 1.0 / w[n - 1 - k];
	free(idx);
	free(K);
	free(M);
	free(G);
	free(w);
	free(A);
	free(B);
	return eng_now() - t0;
}

/* The same FEM buckling problem in band storage (kd = 3: two dofs per node, neighbours only),
 * assembled directly into bands and solved by dsbgv: O(n) memory and O(n^2) work instead of
 * the dense O(n^3), the strongest plain-LAPACK baseline for this problem. */
/* CPU seconds of this process: on a machine shared with other jobs the wall clock of a run
 * includes its waits for a core, its CPU time does not (every solver here is single-threaded
 * with OPENBLAS_NUM_THREADS=1) */
static double cpu_now(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double fem_buckling_banded(const fem_chain *c, int nl, double *P)
{
	double t0 = eng_now();
	enum { KD = 3, LD = KD + 1 };
	int N = 2 * fem_chain_nodes(c), n = 0;
	int *map = malloc(sizeof(int) * (size_t)N), *idx = malloc(sizeof(int) * (size_t)N);
	int nf = fem_chain_free_dofs(c, idx);
	for (int g = 0; g < N; g++)
		map[g] = -1;
	for (int q = 0; q < nf; q++)
		map[idx[q]] = n++;
	double *A = calloc((size_t)LD * n, sizeof(double)), *B = calloc((size_t)LD * n, sizeof(double));
	double *w = malloc(sizeof(double) * (size_t)n);
	double wtot = 0, wabove = 0;
	for (int i = 0; i < c->nseg; i++)
		wtot += c->weight[i] * c->seg[i].L;
	int e0 = 0;
	/* upper band: entry (r, s), r <= s, at [KD + r - s + LD s] */
#define BAND(M, r, s) (M)[KD + (r) - (s) + LD * (s)]
	for (int i = 0; i < c->nseg; i++) {
		fem_beam b = c->seg[i];
		double h = b.L / c->nel[i];
		for (int e = 0; e < c->nel[i]; e++) {
			b.P = c->distributed ? -(wtot - wabove - c->weight[i] * (e + 0.5) * h) : 0.0;
			double Ke[16], Kge[16], Mw[16], Mr[16];
			fem_elem(&b, h, Ke, Kge, Mw, Mr);
			for (int q = 0; q < 4; q++)
				for (int p = 0; p <= q; p++) {
					int r = map[2 * (e0 + e) + p], s2 = map[2 * (e0 + e) + q];
					if (r < 0 || s2 < 0)
						continue;
					int lo = r < s2 ? r : s2, hi = r < s2 ? s2 : r;
					BAND(B, lo, hi) += Ke[p + 4 * q];
					BAND(A, lo, hi) -= Kge[p + 4 * q];
				}
		}
		e0 += c->nel[i];
		wabove += c->weight[i] * b.L;
	}
	for (int k = 0; k < c->nspr; k++) {
		int g = map[2 * fem_node_at(c, c->spr_at[k])];
		if (g >= 0 && isfinite(c->spr_k[k]))
			BAND(B, g, g) += c->spr_k[k];
	}
#undef BAND
	int st = LAPACKE_dsbgv(LAPACK_COL_MAJOR, 'N', 'U', n, KD, KD, A, LD, B, LD, w, NULL, 1);
	for (int k = 0; k < nl; k++)
		P[k] = st || !(w[n - 1 - k] > 0) ? NAN : 1.0 / w[n - 1 - k];
	free(map);
	free(idx);
	free(A);
	free(B);
	free(w);
	return eng_now() - t0;
}

/* IDSM Campbell: the sorted frequencies of each speed (Hz) into f[speed][k]. */
static int idsm_campbell(const eng_model *m, double rtol, const double *rpm, double f[][NCAMP])
{
	eng_lateral_params p = {.modes = NCAMP, .shape_points = 41, .rtol = rtol};
	eng_campbell *c = NULL;
	int st = eng_campbell_lateral(m, &p, ENG_SWEEP_RPM, rpm, NSPEED, NULL, &c);
	for (int s = 0; s < NSPEED && !st; s++) {
		int n = 0;
		double v[64];
		for (int k = 0; k < c->ncurves && n < 64; k++)
			if (isfinite(c->curves[k].frequency_hz[s]))
				v[n++] = c->curves[k].frequency_hz[s];
		qsort(v, (size_t)n, sizeof(double), cmp_double);
		for (int k = 0; k < NCAMP; k++)
			f[s][k] = k < n ? v[k] : NAN;
	}
	eng_campbell_free(c);
	return st;
}

static void bench_campbell(void)
{
	eng_model m = table41();
	double rpm[NSPEED], ref[NSPEED][NCAMP], got[NSPEED][NCAMP], ff[NCAMP];
	for (int s = 0; s < NSPEED; s++)
		rpm[s] = RPM_MAX * s / (NSPEED - 1);
	if (idsm_campbell(&m, 1e-12, rpm, ref)) {
		printf("campbell.lateral: engine failed\n");
		return;
	}
	int reps = 0;
	double t0 = eng_now(), t_idsm;
	do {
		idsm_campbell(&m, 1e-6, rpm, got);
		reps++;
	} while ((t_idsm = eng_now() - t0) < 1.0);
	t_idsm /= reps;
	double worst = 0;
	for (int s = 0; s < NSPEED; s++)
		for (int k = 0; k < NCAMP; k++)
			worst = fmax(worst, fabs(got[s][k] / ref[s][k] - 1));
	/* refine at the top speed (the largest gyroscopic term) */
	double per = 1, err = 1, t_one = 0;
	for (; per <= 16; per *= 2) {
		fem_chain c = to_fem(&m, per, 0);
		t_one = fem_campbell_point(&c, rpm[NSPEED - 1], NCAMP, ff);
		err = 0;
		for (int k = 0; k < NCAMP; k++)
			err = fmax(err, fabs(ff[k] / ref[NSPEED - 1][k] - 1));
		if (err < TARGET)
			break;
	}
	if (!(err < TARGET)) {
		printf("campbell.lateral: the FEM did not reach %g by h = 1/16 m (%.1e)\n", TARGET, err);
		return;
	}
	/* The converged mesh costs the same at every speed (same matrices, one dgeev); a full
	 * sweep of 41 dense solves would hold a shared core for minutes, so FEM_TIMED speeds
	 * (first, middle, last) are solved and checked and the sweep time is their mean x 41. */
	fem_chain c = to_fem(&m, per, 0);
	int sp[FEM_TIMED] = {0, NSPEED / 2, NSPEED - 1};
	double t_sum = t_one, err_all = err;
	for (int q = 0; q < FEM_TIMED - 1; q++) {
		t_sum += fem_campbell_point(&c, rpm[sp[q]], NCAMP, ff);
		for (int k = 0; k < NCAMP; k++)
			err_all = fmax(err_all, fabs(ff[k] / ref[sp[q]][k] - 1));
	}
	double t_fem = t_sum / FEM_TIMED * NSPEED;
	printf("campbell.lateral Table 4.1 BHA, %d whirl frequencies at %d speeds (0-%g rpm):\n", NCAMP,
	       NSPEED, RPM_MAX);
	printf("  IDSM  (rtol 1e-6, worst error %.1e, MAC tracking incl.): %10.1f ms\n", worst, 1e3 * t_idsm);
	printf("  FEM   dgeev state space, %d dofs (h = %.3g m, worst error %.1e; %d of %d speeds "
	       "solved, x %d/%d): %10.1f ms\n",
	       2 * free_dofs(&c), 1.0 / per, err_all, FEM_TIMED, NSPEED, NSPEED, FEM_TIMED, 1e3 * t_fem);
	printf("  ratio FEM / IDSM: %.0fx (target >= 20x)\n", t_fem / t_idsm);
}

static void bench_buckling(void)
{
	eng_model m = table45();
	eng_buckling_params bp = {
	    .loads = NLOADS, .axial_load = ENG_LOAD_DISTRIBUTED, .shape_points = 21, .rtol = 1e-12};
	eng_buckling_result *r = NULL;
	double ref[NLOADS], P[NLOADS];
	if (eng_buckling(&m, &bp, NULL, &r) || r->nloads != NLOADS) {
		printf("buckling: engine failed\n");
		eng_buckling_result_free(r);
		return;
	}
	for (int k = 0; k < NLOADS; k++)
		ref[k] = r->loads[k].load_n;
	eng_buckling_result_free(r);
	bp.rtol = 1e-6;
	/* the best of the runs within 1 s, as the FEM's best of 5: on a shared machine the
	 * minimum is the cost of the method, the mean that of the neighbours */
	double t0 = eng_now(), t_idsm = INFINITY, c_idsm = INFINITY, worst = 0;
	do {
		r = NULL;
		double t1 = eng_now(), c1 = cpu_now();
		if (!eng_buckling(&m, &bp, NULL, &r))
			for (int k = 0; k < NLOADS && k < r->nloads; k++)
				worst = fmax(worst, fabs(r->loads[k].load_n / ref[k] - 1));
		t_idsm = fmin(t_idsm, eng_now() - t1);
		c_idsm = fmin(c_idsm, cpu_now() - c1);
		eng_buckling_result_free(r);
	} while (eng_now() - t0 < 1.0);
	/* the mesh: refined by doubling with the banded solve (dsbgv, O(n^2)) until every load is
	 * within TARGET; the dense solve (dsygv, O(n^3)) of the same mesh is timed too while it
	 * fits in a shared core's minute (up to DENSE_MAX_DOFS dofs) */
	double per = 0.5, err = 1, t_band = INFINITY, Pb[NLOADS];
	int dofs = 0;
	for (; per <= 128; per *= 2) {
		fem_chain c = to_fem(&m, per, 1);
		t_band = fem_buckling_banded(&c, NLOADS, Pb);
		dofs = 2 * fem_chain_nodes(&c);
		err = 0;
		for (int k = 0; k < NLOADS; k++)
			err = fmax(err, fabs(Pb[k] / ref[k] - 1));
		if (err < TARGET)
			break;
	}
	if (!(err < TARGET)) {
		printf("buckling: the FEM did not reach %g by h = 1/128 m (%.1e)\n", TARGET, err);
		return;
	}
	fem_chain c = to_fem(&m, per, 1);
	double c_band = INFINITY;
	for (int q = 0; q < 4; q++) {
		double c1 = cpu_now();
		t_band = fmin(t_band, fem_buckling_banded(&c, NLOADS, Pb));
		c_band = fmin(c_band, cpu_now() - c1);
	}
	double t_fem = -1, dband = 0;
	if (dofs <= DENSE_MAX_DOFS) {
		t_fem = fem_buckling(&c, NLOADS, P);
		for (int k = 0; k < NLOADS; k++)
			dband = fmax(dband, fabs(Pb[k] / P[k] - 1));
	}
	printf("buckling Table 4.5 BHA, 3 stabilizers, own weight, first %d critical WOBs:\n", NLOADS);
	printf("  IDSM  (rtol 1e-6, worst error %.1e, shapes of 21 points): %10.2f ms\n", worst,
	       1e3 * t_idsm);
	printf("  FEM   dsbgv banded, %d dofs (h = %.3g m, worst error %.1e): %10.1f ms\n", dofs, 1.0 / per, err,
	       1e3 * t_band);
	printf("  ratio banded FEM / IDSM: %.1fx (target >= 20x); in CPU time %.2f ms / %.1f ms: %.1fx\n",
	       t_band / t_idsm, 1e3 * c_idsm, 1e3 * c_band, c_band / c_idsm);
	if (t_fem > 0)
		printf("  FEM   dsygv dense, same mesh (vs banded %.1e): %10.1f ms; ratio %.0fx\n", dband,
		       1e3 * t_fem, t_fem / t_idsm);
	else
		printf("  FEM   dsygv dense: not run (%d dofs > %d: O(n^3))\n", dofs, DENSE_MAX_DOFS);
}

int main(void)
{
	if (!getenv("BENCH_NO_CAMPBELL"))
		bench_campbell();
	bench_buckling();
	return 0;
}
