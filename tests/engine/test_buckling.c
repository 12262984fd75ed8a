/* tests/engine/test_buckling.c: critical loads of the BHA (engine/lat_buckling.c) against
 * Euler columns with each boundary pair, Engesser's shear column, Greenhill's self-weight
 * column (q L^3/EI = 7.837), fine-mesh FEMs with geometric stiffness (the Table 4.5 geometry;
 * the Table 4.1 BHA with every critical load below a bound matched and counted), and eq. 4.21. */
#include "check.h"
#include "lat_fem.h"
#include "lateral.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static eng_section secs[6];
static eng_component comps[8];

/* One uniform section of length L: outer/inner radii ro, ri; shear coefficient kap (0: a
 * shear-rigid Euler-Bernoulli column, G = 1e30 Pa: P/kGA < 1e-20). */
static eng_model column(double L, double ro, double ri, double kap, double rho)
{
	eng_material mat = {210e9, kap > 0 ? 81e9 : 1e30, rho, 0.3, kap > 0 ? kap : 0.5};
	secs[0] =
	    (eng_section){.length = L, .outer_diameter = 2 * ro, .inner_diameter = 2 * ri, .material = mat};
	eng_model m = {.nsections = 1, .sections = secs};
	return m;
}

static int loads_of(const eng_model *m, eng_axial_load al, int follows, int n, double *P, double *top_len)
{
	eng_buckling_params p = {
	    .loads = n, .axial_load = al, .top_follows_wob = follows, .shape_points = 21, .rtol = 1e-12};
	eng_buckling_result *r = NULL;
	int st = eng_buckling(m, &p, NULL, &r);
	if (st)
		return st;
	for (int k = 0; k < r->nloads; k++) {
		P[k] = r->loads[k].load_n;
		if (top_len)
			top_len[k] = r->loads[k].top_length_m;
	}
	st = r->nloads == n ? 0 : -1;
	eng_buckling_result_free(r);
	return st;
}

static void test_euler(void)
{
	/* Euler-Bernoulli column (shear coefficient 0), 12.7 m of 6.75 in x 2.8125 in collar */
	double L = 12.7, ro = 0.085725, ri = 0.071438;
	double EI = 210e9 * 0.25 * M_PI * (pow(ro, 4) - pow(ri, 4));
	struct {
		const char *name;
		eng_lateral_bc top, bit;
		double kl[4]; /* k L = sqrt(P/EI) L of the first four critical loads */
	} cs[8] = {
	    {"clamped top, free bit",
	     ENG_LAT_CLAMPED,
	     ENG_LAT_FREE,
	     {M_PI / 2, 3 * M_PI / 2, 5 * M_PI / 2, 7 * M_PI / 2}},
	    {"pinned-pinned", ENG_LAT_PINNED, ENG_LAT_PINNED, {M_PI, 2 * M_PI, 3 * M_PI, 4 * M_PI}},
	    /* 2 - 2 cos kL - kL sin kL = 0: kL = 2 n pi or tan(kL/2) = kL/2 */
	    {"clamped-clamped",
	     ENG_LAT_CLAMPED,
	     ENG_LAT_CLAMPED,
	     {2 * M_PI, 2 * 4.49340946, 4 * M_PI, 2 * 7.72525184}},
	    /* tan kL = kL */
	    {"clamped top, pinned bit",
	     ENG_LAT_CLAMPED,
	     ENG_LAT_PINNED,
	     {4.49340946, 7.72525184, 10.90412166, 14.06619391}},
	    /* sway column: rotation fixed at both ends, the top free to move: sin kL = 0 */
	    {"guided top, clamped bit",
	     ENG_LAT_GUIDED,
	     ENG_LAT_CLAMPED,
	     {M_PI, 2 * M_PI, 3 * M_PI, 4 * M_PI}},
	    /* the flagpole the other way up: clamped at the bit, the top free */
	    {"free top, clamped bit",
	     ENG_LAT_FREE,
	     ENG_LAT_CLAMPED,
	     {M_PI / 2, 3 * M_PI / 2, 5 * M_PI / 2, 7 * M_PI / 2}},
	    /* tan kL = kL, as clamped-pinned */
	    {"pinned top, clamped bit",
	     ENG_LAT_PINNED,
	     ENG_LAT_CLAMPED,
	     {4.49340946, 7.72525184, 10.90412166, 14.06619391}},
	    /* w'(0) = w'''(0) = 0, w(L) = w''(L) = 0: w = cos kx with cos kL = 0 */
	    {"guided top, pinned bit",
	     ENG_LAT_GUIDED,
	     ENG_LAT_PINNED,
	     {M_PI / 2, 3 * M_PI / 2, 5 * M_PI / 2, 7 * M_PI / 2}},
	};
	for (int k = 0; k < 8; k++) {
		eng_model m = column(L, ro, ri, 0.0, 7800);
		m.top.lateral.kind = cs[k].top;
		m.bit.lateral.kind = cs[k].bit;
		double P[4];
		int st = loads_of(&m, ENG_LOAD_UNIFORM, 0, 4, P, NULL);
		for (int q = 0; q < 4; q++) {
			char name[96];
			double want = EI * pow(cs[k].kl[q] / L, 2);
			snprintf(name, sizeof name, "Euler %s P%d", cs[k].name, q + 1);
			/* roots to 1e-12, closed-form k L to 9 digits: 2e-8 */
			CHECK_REL(st ? NAN : P[q], want, 2e-8, name);
		}
	}
}

static void test_engesser(void)
{
	/* a stubby 2.9 m of 8 in collar, pinned-pinned, Timoshenko: P = PE / (1 + PE/kGA) with
	 * the compression acting on the total slope (lateral.h); shear lowers P1 by 2.7 %. */
	double L = 2.9, ro = 0.1016, ri = 0.071438;
	eng_model m = column(L, ro, ri, 0.5, 7800);
	m.top.lateral.kind = ENG_LAT_PINNED;
	m.bit.lateral.kind = ENG_LAT_PINNED;
	double EI = 210e9 * 0.25 * M_PI * (pow(ro, 4) - pow(ri, 4));
	double ks = 0.5 * 81e9 * M_PI * (ro * ro - ri * ri);
	double P[3];
	int st = loads_of(&m, ENG_LOAD_UNIFORM, 0, 3, P, NULL);
	for (int n = 1; n <= 3; n++) {
		double PE = EI * pow(n * M_PI / L, 2);
		CHECK_REL(st ? NAN : P[n - 1], PE / (1 + PE / ks), 1e-9, "Engesser shear column");
	}
}

static void test_greenhill(void)
{
	/* Greenhill: a column clamped at its foot, free at its head, buckles under its own
	 * weight when q L^3/EI = 7.8373. With the bit clamped, the top free and the load
	 * distributed, the length set by Greenhill's constant makes the first critical WOB
	 * the column's own weight (no compression left at the top). */
	double ro = 0.0635, ri = 0.0540, rho = 7850, g = ENG_STANDARD_GRAVITY;
	double A = M_PI * (ro * ro - ri * ri), EI = 210e9 * 0.25 * M_PI * (pow(ro, 4) - pow(ri, 4));
	double q = rho * A * g, L = cbrt(7.8373 * EI / q);
	eng_model m = column(L, ro, ri, 0.0, rho);
	m.top.lateral.kind = ENG_LAT_FREE;
	m.bit.lateral.kind = ENG_LAT_CLAMPED;
	double P[1], top[1];
	int st = loads_of(&m, ENG_LOAD_DISTRIBUTED, 0, 1, P, NULL);
	/* the constant to 5 digits (5e-5) and the piecewise-constant load (step 0.5 % of the
	 * weight, midpoint values: O(1e-5)): 2e-4 */
	CHECK_REL(st ? NAN : P[0], q * L, 2e-4, "Greenhill q L^3/EI = 7.837: first WOB = weight");
	/* eq. 4.21 on the same column: its length follows the WOB (L = WOB/q) */
	st = loads_of(&m, ENG_LOAD_DISTRIBUTED, 1, 1, P, top);
	CHECK_REL(st ? NAN : P[0], q * L, 2e-4, "eq. 4.21 single section: Greenhill WOB");
	CHECK_REL(st ? NAN : top[0], L, 2e-4, "eq. 4.21 single section: Greenhill length");
}

/* The Table 4.5 BHA with a fixed top length L3 (thesis sec. 4.3.3): radii R1 = 0.1397 m
 * over 10 m at the bit, R2 = 0.1143 m over 20 m, R3 = 0.1016 m at the top, bores 0.07143 m. */
static eng_model bha45(double L3, int nstab, const double *stab_from_bit)
{
	eng_material mat = {210e9, 81e9, 7800, 0.3, 0.5};
	double len[3] = {L3, 20, 10}, R[3] = {0.1016, 0.1143, 0.1397};
	for (int i = 0; i < 3; i++)
		secs[i] = (eng_section){.length = len[i],
					.outer_diameter = 2 * R[i],
					.inner_diameter = 2 * 0.07143,
					.material = mat};
	double Ltot = L3 + 30;
	for (int k = 0; k < nstab; k++)
		comps[k] = (eng_component){
		    .type = ENG_COMP_STABILIZER, .at = Ltot - stab_from_bit[k], .stiffness = 1e6};
	eng_model m = {.nsections = 3, .sections = secs, .ncomponents = nstab, .components = comps};
	m.top.lateral.kind = ENG_LAT_CLAMPED;
	m.bit.lateral.kind = ENG_LAT_PINNED;
	return m;
}

static fem_chain bha45_fem(const eng_model *m, double per_m)
{
	fem_chain c = {0};
	c.nseg = m->nsections;
	for (int i = 0; i < m->nsections; i++) {
		eng_beam_section p;
		eng_beam_section_props(m, &m->sections[i], ENG_STANDARD_GRAVITY, &p);
		c.seg[i] = (fem_beam){m->sections[i].length, p.ei, p.ks, p.mass, p.rot, 0, 0, 0, 1};
		c.weight[i] = p.weight;
		c.nel[i] = (int)ceil(m->sections[i].length * per_m);
	}
	c.distributed = 1;
	for (int k = 0; k < m->ncomponents; k++) {
		c.spr_at[c.nspr] = m->components[k].at;
		c.spr_k[c.nspr++] = m->components[k].stiffness;
	}
	c.top_fix = 3u;
	c.bit_fix = 1u;
	return c;
}

/* FEM critical WOBs: K0 v = WOB (-Kg) v over the free dofs, with K0 the stiffness at WOB 0
 * (positive definite: the supports hold the unloaded string, its own weight only stretches
 * it) as the metric of dsygv: (-Kg) v = (1/WOB) K0 v; -Kg is only semi-definite, so the
 * largest positive 1/WOB are the lowest loads. */
static int fem_buckling(const fem_chain *c, int nev, double *P)
{
	int N = 2 * fem_chain_nodes(c), st = -1;
	double *K = malloc(sizeof(double) * N * N), *M = malloc(sizeof(double) * N * N);
	double *G = malloc(sizeof(double) * N * N), *A = malloc(sizeof(double) * N * N);
	double *B = malloc(sizeof(double) * N * N), *ev = malloc(sizeof(double) * N);
	int *idx = calloc((size_t)N, sizeof(int));
	if (K && M && G && A && B && ev && idx) {
		fem_chain_assemble(c, K, M, G);
		int n = fem_chain_free_dofs(c, idx);
		fem_reduce(N, G, n, idx, A);
		fem_reduce(N, K, n, idx, B);
		for (int i = 0; i < n * n; i++)
			A[i] = -A[i];
		if (!LAPACKE_dsygv(LAPACK_COL_MAJOR, 1, 'N', 'L', n, A, n, B, n, ev)) {
			int q = 0;
			for (int k = 0; k < nev && k < n && ev[n - 1 - k] > 0; k++, q++)
				P[k] = 1.0 / ev[n - 1 - k];
			st = q >= nev ? 0 : -1;
		}
	}
	free(K);
	free(M);
	free(G);
	free(A);
	free(B);
	free(ev);
	free(idx);
	return st;
}

/* FEM count of critical loads below WOB: negative eigenvalues of K0 + WOB Kg. */
static int fem_buckling_count(const fem_chain *c, double wob)
{
	int N = 2 * fem_chain_nodes(c), neg = -1;
	double *K = malloc(sizeof(double) * N * N), *M = malloc(sizeof(double) * N * N);
	double *G = malloc(sizeof(double) * N * N), *A = malloc(sizeof(double) * N * N);
	int *idx = calloc((size_t)N, sizeof(int));
	if (K && M && G && A && idx) {
		fem_chain_assemble(c, K, M, G);
		for (int i = 0; i < N * N; i++)
			K[i] += wob * G[i];
		int n = fem_chain_free_dofs(c, idx);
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

static void test_bha_vs_fem(void)
{
	/* stabilizers 2 m, 10 m (a junction) and 21 m above the bit (on FEM nodes); L3 = 47.6 m */
	static const double stab[3] = {2.0, 10.0, 21.0};
	eng_model m = bha45(47.6, 3, stab);
	double P[6], F1[6], F2[6];
	int st = loads_of(&m, ENG_LOAD_DISTRIBUTED, 0, 6, P, NULL);
	fem_chain c = bha45_fem(&m, 3.0), c2 = c;
	for (int i = 0; i < c2.nseg; i++)
		c2.nel[i] *= 2;
	int fs = fem_buckling(&c, 6, F1) | fem_buckling(&c2, 6, F2);
	for (int k = 0; k < 6; k++) {
		/* h = 1/3 m and 1/6 m, Richardson: residual ~ (k h)^4 ~ 1e-7; the engine's load
		 * steps (0.5 % of the weight per sub-element, midpoint values) add ~1e-5 */
		double ref = (4 * F2[k] - F1[k]) / 3;
		CHECK_REL(st || fs ? NAN : P[k], ref, 1e-4, "Table 4.5 BHA, 3 stabilizers: vs FEM");
	}
	/* none missed: the WW count equals the FEM count between and around the loads */
	int agree = !st;
	for (int k = 0; k < 5 && agree; k++) {
		double mid = 0.5 * (P[k] + P[k + 1]);
		eng_lateral_opts o = {.param = ENG_BEAM_LOAD, .whirl = 1, .axial_load = ENG_LOAD_DISTRIBUTED};
		eng_chain *ch = NULL;
		int J = -1;
		if (!eng_lateral_chain_alloc(&m, &o, NULL, 0, NULL, 0, &ch, NULL))
			eng_chain_count(ch, mid, &J);
		eng_chain_free(ch);
		int F = fem_buckling_count(&c2, mid);
		agree = J == k + 1 && F == k + 1;
		if (!agree)
			printf("# at %.1f N: engine %d fem %d want %d\n", mid, J, F, k + 1);
	}
	CHECK(agree, "buckling: WW count equals the FEM count between the first six loads");
	/* the compression is relieved upward: a uniform WOB is more severe */
	double U[1];
	st = loads_of(&m, ENG_LOAD_UNIFORM, 0, 1, U, NULL);
	CHECK(!st && U[0] < P[0], "uniform compression buckles earlier (%.0f N < %.0f N)", U[0], P[0]);
}

/* The Table 4.1 BHA (sec. 4.2.5) as a column: clamped top, pinned bit, uniform compression,
 * its four junction stabilizers (the second rigid) and a fifth inside section c2 (45/80 of
 * it: a node of both FEM meshes). Every critical load below BOUND must be found: the
 * engine's list, its count below the bound and the FEM's inertia count at the bound agree,
 * and each load matches the FEM pairwise. */
static void test_all_below_bound(void)
{
	static const double len[5] = {3.81, 19.812, 10.67, 10.67, 6.238};
	static const double od[5] = {0.17145, 0.17145, 0.17145, 0.2032, 0.2032};
	const double BOUND = 4.1e6; /* N: nine loads, the tenth 5 % above */
	eng_material mat = {210e9, 81e9, 7800, 0.3, 0.5};
	double at = 0;
	for (int i = 0; i < 5; i++) {
		secs[i] = (eng_section){
		    .length = len[i], .outer_diameter = od[i], .inner_diameter = 0.142876, .material = mat};
		at += len[i];
		if (i < 4)
			comps[i] = (eng_component){.type = ENG_COMP_STABILIZER, .at = at, .stiffness = 1e6};
	}
	comps[1].stiffness = INFINITY;
	comps[4] =
	    (eng_component){.type = ENG_COMP_STABILIZER, .at = 3.81 + 19.812 * 45 / 80, .stiffness = 3.7e6};
	eng_model m = {.nsections = 5, .sections = secs, .ncomponents = 5, .components = comps};
	m.top.lateral.kind = ENG_LAT_CLAMPED;
	m.bit.lateral.kind = ENG_LAT_PINNED;
	eng_buckling_params bp = {
	    .loads = 64, .max_load = BOUND, .axial_load = ENG_LOAD_UNIFORM, .shape_points = 5, .rtol = 1e-12};
	eng_buckling_result *r = NULL;
	int st = eng_buckling(&m, &bp, NULL, &r);
	fem_chain c = bha45_fem(&m, 4.0), c2 = c;
	c.distributed = c2.distributed = 0;
	for (int i = 0; i < c2.nseg; i++)
		c2.nel[i] *= 2;
	int n = st ? -1 : r->nloads, F = fem_buckling_count(&c2, BOUND);
	CHECK(!st && n >= 8 && n == r->count_below_max && n == F,
	      "Table 4.1 column: %d critical loads below %.3g N, engine count %d, FEM count %d", n, BOUND,
	      st ? -1 : r->count_below_max, F);
	double F1[64], F2[64];
	int fs = n > 0 ? fem_buckling(&c, n, F1) | fem_buckling(&c2, n, F2) : -1;
	for (int k = 0; k < n; k++) {
		char name[80];
		/* h = 1/4 m and 1/8 m, Richardson: the residual of the h^2 extrapolation grows with
		 * the load's wave number, (k h)^4 ~ 1e-5 at the highest here: 1e-4 */
		snprintf(name, sizeof name, "Table 4.1 column P%d vs FEM (Richardson)", k + 1);
		CHECK_REL(fs ? NAN : r->loads[k].load_n, (4 * F2[k] - F1[k]) / 3, 1e-4, name);
	}
	/* counted: the engine's and the FEM's counts agree between consecutive loads */
	int agree = n > 0;
	eng_lateral_opts o = {.param = ENG_BEAM_LOAD, .whirl = 1, .axial_load = ENG_LOAD_UNIFORM};
	eng_chain *ch = NULL;
	if (agree && eng_lateral_chain_alloc(&m, &o, NULL, 0, NULL, 0, &ch, NULL))
		agree = 0;
	for (int k = 0; agree && k < n; k++) {
		double mid = k + 1 < n ? 0.5 * (r->loads[k].load_n + r->loads[k + 1].load_n)
				       : 0.5 * (r->loads[k].load_n + BOUND);
		int J = -1;
		eng_chain_count(ch, mid, &J);
		int Fm = fem_buckling_count(&c2, mid);
		agree = J == k + 1 && Fm == k + 1;
		if (!agree)
			printf("# at %.1f N: engine %d fem %d want %d\n", mid, J, Fm, k + 1);
	}
	eng_chain_free(ch);
	CHECK(agree, "Table 4.1 column: WW and FEM counts agree between all loads below the bound");
	eng_buckling_result_free(r);
}

static void test_rigid_stabilizer(void)
{
	/* a rigid stabilizer (fixed lateral dof) is the limit of a stiff one */
	static const double stab[2] = {1.5, 21.3};
	eng_model m = bha45(30.0, 2, stab);
	comps[0].stiffness = INFINITY;
	double Pr[2], Ps[2];
	int st = loads_of(&m, ENG_LOAD_DISTRIBUTED, 0, 2, Pr, NULL);
	comps[0].stiffness = 1e12;
	st |= loads_of(&m, ENG_LOAD_DISTRIBUTED, 0, 2, Ps, NULL);
	/* a 1e12 N/m spring deflects by P/k: relative effect below 1e-5 here */
	CHECK_REL(st ? NAN : Pr[0], Ps[0], 1e-5, "rigid stabilizer = 1e12 N/m spring, P1");
	CHECK_REL(st ? NAN : Pr[1], Ps[1], 1e-5, "rigid stabilizer = 1e12 N/m spring, P2");
}

static void test_eq_4_21(void)
{
	/* eq. 4.21 on the Table 4.5 BHA: each critical WOB must be a critical load of the fixed
	 * geometry built with the top length it reports, and of no shorter one. */
	static const double stab[2] = {1.5, 21.3};
	eng_model m = bha45(5.0, 2, stab); /* L3 is replaced by eq. 4.21 */
	double P[3], top[3];
	int st = loads_of(&m, ENG_LOAD_DISTRIBUTED, 1, 3, P, top);
	CHECK(!st && P[0] < P[1] && P[1] < P[2], "eq. 4.21: three increasing critical WOBs");
	for (int k = 0; k < 3 && !st; k++) {
		/* the weight of the string with that top length equals the WOB */
		eng_model mk = bha45(top[k], 2, stab);
		double W = 0;
		for (int i = 0; i < 3; i++) {
			eng_beam_section p;
			eng_beam_section_props(&mk, &mk.sections[i], ENG_STANDARD_GRAVITY, &p);
			W += p.weight * mk.sections[i].length;
		}
		CHECK_REL(W, P[k], 1e-9, "eq. 4.21: string weight = WOB");
		eng_buckling_params bp = {.loads = 8,
					  .max_load = P[k] * 1.01,
					  .axial_load = ENG_LOAD_DISTRIBUTED,
					  .shape_points = 5,
					  .rtol = 1e-12};
		eng_buckling_result *r = NULL;
		double best = INFINITY;
		if (!eng_buckling(&mk, &bp, NULL, &r))
			for (int q = 0; q < r->nloads; q++)
				best = fmin(best, fabs(r->loads[q].load_n / P[k] - 1));
		eng_buckling_result_free(r);
		/* bisection to 1e-12 on a count whose geometry moves with the load: 1e-8 */
		CHECK(best < 1e-8, "eq. 4.21 P%d = %.1f N is a critical load of its own geometry (%.1e)",
		      k + 1, P[k], best);
	}
}

static void test_eq_4_21_refused(void)
{
	/* a pinned top has no load-monotone extension (lat_buckling.c): refused, not guessed */
	static const double stab[1] = {1.5};
	eng_model m = bha45(5.0, 1, stab);
	m.top.lateral.kind = ENG_LAT_PINNED;
	eng_buckling_params p = {
	    .loads = 1, .axial_load = ENG_LOAD_DISTRIBUTED, .top_follows_wob = 1, .shape_points = 5};
	eng_buckling_result *r = NULL;
	int st = eng_buckling(&m, &p, NULL, &r);
	CHECK(st == ENG_EUNSUPPORTED && r == NULL, "eq. 4.21 with a pinned top is refused (%d)", st);
	eng_buckling_result_free(r);
}

static void test_shapes(void)
{
	/* the buckled shape of the pinned-pinned Euler column is sin(n pi x/L) */
	eng_model m = column(12.7, 0.085725, 0.071438, 0.0, 7800);
	m.top.lateral.kind = ENG_LAT_PINNED;
	m.bit.lateral.kind = ENG_LAT_PINNED;
	eng_buckling_params p = {.loads = 2, .shape_points = 33, .rtol = 1e-12};
	eng_buckling_result *r = NULL;
	int st = eng_buckling(&m, &p, NULL, &r);
	for (int k = 0; k < 2 && !st; k++) {
		double err = 0;
		eng_buckling_mode *b = &r->loads[k];
		/* sign: positive at the peak, so compare with |sin| sign-matched at the peak */
		int ip = 0;
		for (int i = 0; i < b->npoints; i++)
			if (fabs(b->value[i]) > fabs(b->value[ip]))
				ip = i;
		double sp = sin((k + 1) * M_PI * b->at_m[ip] / 12.7);
		for (int i = 0; i < b->npoints; i++) {
			double want = sin((k + 1) * M_PI * b->at_m[i] / 12.7) / sp;
			err = fmax(err, fabs(b->value[i] - want));
		}
		/* both normalised at the same sample; the shape is exact up to the root (1e-12) */
		CHECK(err < 1e-6, "buckled shape %d is sin(%d pi x/L) (%.1e)", k + 1, k + 1, err);
	}
	eng_buckling_result_free(r);
}

/* The closed-form beam-column piece (beam.c, column_transfer: the buckling chain's elements)
 * against the general path, the 4x4 exponential of the same ODE: a frequency element at
 * omega = 0 with the same axial load has k2 = r2 = 0 and P = load, so its D and J0 must agree.
 * Compression past the first clamped-clamped loads (J0 > 0, several doublings), tension, 0,
 * Timoshenko and Euler-Bernoulli; 1e-10 of the largest entry (both are exact to rounding,
 * through ~20 condensations). */
static void test_column_closed_form(void)
{
	const double loads[] = {0, 2.5e5, 1.1e6, 9e6, -3e6};
	for (int sh = 0; sh < 2; sh++)
		for (size_t q = 0; q < sizeof loads / sizeof *loads; q++) {
			eng_beam bl = {.length = 9.5, .ei = 4.2e6, .ks = sh ? 1.4e9 : INFINITY, .mass = 200,
				       .rot = 0.5, .load = loads[q] - 1e5, .load_rate = 1, .param = ENG_BEAM_LOAD};
			eng_beam bf = bl;
			bf.param = ENG_BEAM_FREQUENCY;
			bf.load = loads[q];
			eng_cplx Dl[16], Df[16];
			int jl = -1, jf = -2;
			int sl = eng_beam_dsm(&bl, 1e5, ENG_UNDAMPED | ENG_WANT_J0, Dl, NULL, &jl);
			int sf = eng_beam_dsm(&bf, 0, ENG_UNDAMPED | ENG_WANT_J0, Df, NULL, &jf);
			double mx = 0, d = 0;
			for (int i = 0; i < 16; i++) {
				mx = fmax(mx, cabs(Df[i]));
				d = fmax(d, cabs(Dl[i] - Df[i]));
			}
			CHECK(!sl && !sf && jl == jf && d <= 1e-10 * mx,
			      "closed-form column (%s, P = %.3g N): D as the exponential's (%.1e), J0 %d = %d",
			      sh ? "Timoshenko" : "Euler-Bernoulli", loads[q], d / mx, jl, jf);
		}
}

int main(void)
{
	test_column_closed_form();
	test_euler();
	test_engesser();
	test_greenhill();
	test_bha_vs_fem();
	test_all_below_bound();
	test_rigid_stabilizer();
	test_eq_4_21();
	test_eq_4_21_refused();
	test_shapes();
	return check_done();
}
