/* tests/engine/test_prop_bar.c: property test of the axial modal analysis on seeded random
 * strings against the exact transfer-matrix roots and an exact Sturm count (prop_bar_ref.h).
 * PROPTEST_SEEDS=N runs N strings (make proptest); make test runs a short default.
 *
 * Strings: 1-12 sections of 0.01-3000 m in mixed units, every axial end (fixed, free,
 * spring from 0 to very stiff, with and without mass), shock subs and masses at junctions,
 * and degenerate ones on purpose: one uniform section, one pipe split into equal or
 * commensurate pieces (a string frequency on a section's clamped-clamped one), symmetric
 * strings, and a band whose top is exactly a natural frequency. Any engine error fails.
 * Tolerances: the engine refines to rtol 1e-12 here and the exact root is bisected to
 * 1e-14, so 1e-8 relative leaves room for the rounding of long strings; where the exact
 * function has no sign change to refine (a root within 1e-3 of another), the FEM root
 * (error below 1e-6 at kh <= 0.02 for the averaged mass) is used with 1e-5. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bar.h"
#include "check.h"
#include "prop_bar_ref.h"
#include "prop_gen.h"

#define MAX_SEC 12
#define DEFAULT_SEEDS 120

typedef struct {
	eng_section sec[MAX_SEC];
	eng_component comp[MAX_SEC];
	eng_model m;
	pb_string ref;
	double cmin; /* slowest wave speed, m/s */
	char what[96];
} bar_case;

static const eng_material steel = {210e9, 80.8e9, 7850, 0.29, 0.833};
static const eng_material alu = {70e9, 26.5e9, 2700, 0.32, 0.833};

static void add_bar(bar_case *c, int i, double L, int pipe, const eng_material *mat)
{
	double od = pg_pipes[pipe][0] * PG_IN, id = pg_pipes[pipe][1] * PG_IN;
	c->sec[i] = (eng_section){.length = L, .outer_diameter = od, .inner_diameter = id, .material = *mat};
	double A = M_PI / 4 * (od * od - id * id);
	c->ref.seg[c->ref.nseg++] = (pb_seg){.kind = PB_BAR, .L = L, .EA = mat->youngs_modulus * A, .rhoA = mat->density * A};
	c->cmin = fmin(c->cmin, sqrt(mat->youngs_modulus / mat->density));
}

static void gen(bar_case *c, uint64_t seed)
{
	pg_rng r;
	pg_seed(&r, seed);
	memset(c, 0, sizeof *c);
	c->cmin = INFINITY;
	int kind = (int)(seed % 6), n = 0;
	int pipe = pg_int(&r, 0, PG_NPIPES - 1);
	const eng_material *mat = pg_u(&r) < 0.8 ? &steel : &alu;
	double lens[MAX_SEC];
	int pipes[MAX_SEC];
	const eng_material *mats[MAX_SEC];
	switch (kind) {
	case 1: /* one uniform section */
		n = 1;
		lens[0] = pg_length(&r, 0.01, 3000);
		snprintf(c->what, sizeof c->what, "uniform");
		break;
	case 2: { /* one pipe in equal pieces */
		n = pg_int(&r, 2, 6);
		double L = pg_length(&r, 1, 1000);
		for (int i = 0; i < n; i++)
			lens[i] = L;
		snprintf(c->what, sizeof c->what, "%d equal pieces", n);
		break;
	}
	case 5: { /* commensurate pieces of one pipe: 100 + 200 style */
		n = pg_int(&r, 2, 4);
		double L = pg_length(&r, 1, 500);
		for (int i = 0; i < n; i++)
			lens[i] = L * pg_int(&r, 1, 3);
		snprintf(c->what, sizeof c->what, "%d commensurate pieces", n);
		break;
	}
	default:
		n = pg_int(&r, 1, MAX_SEC);
		for (int i = 0; i < n; i++)
			lens[i] = pg_length(&r, 0.01, 3000);
		snprintf(c->what, sizeof c->what, "%d random sections", n);
		break;
	}
	for (int i = 0; i < n; i++) {
		int mixed = kind == 0 || kind == 3 || kind == 4;
		pipes[i] = mixed ? pg_int(&r, 0, PG_NPIPES - 1) : pipe;
		mats[i] = mixed && pg_u(&r) < 0.2 ? &alu : mat;
	}
	if (kind == 3) { /* symmetric */
		for (int i = 0; i < n / 2; i++) {
			lens[n - 1 - i] = lens[i];
			pipes[n - 1 - i] = pipes[i];
			mats[n - 1 - i] = mats[i];
		}
		snprintf(c->what, sizeof c->what, "symmetric %d sections", n);
	}
	/* components at junctions (random strings only: the others stay degenerate) */
	double x = 0;
	int nc = 0;
	for (int i = 0; i < n; i++) {
		add_bar(c, i, lens[i], pipes[i], mats[i]);
		x += lens[i];
		if (i + 1 < n && (kind == 0 || kind == 4) && pg_u(&r) < 0.3) {
			eng_component *q = &c->comp[nc++];
			memset(q, 0, sizeof *q);
			q->at = x;
			q->torsional_stiffness = INFINITY;
			if (pg_u(&r) < 0.5) {
				q->type = ENG_COMP_SHOCK_SUB;
				q->stiffness = pg_log(&r, 1e5, 1e10);
				c->ref.seg[c->ref.nseg++] = (pb_seg){.kind = PB_SPRING, .k = q->stiffness};
			} else {
				q->type = ENG_COMP_MASS;
				q->mass = pg_log(&r, 10, 5000);
				c->ref.seg[c->ref.nseg++] = (pb_seg){.kind = PB_MASS, .m = q->mass};
			}
		}
	}
	c->m = (eng_model){.nsections = n, .sections = c->sec, .ncomponents = nc, .components = c->comp};
	/* ends: free (the model's default), fixed, or a spring 0 .. very stiff with a mass */
	for (int e = 0; e < 2; e++) {
		eng_end1 *end = e == 0 ? &c->m.top.axial : &c->m.bit.axial;
		double u = pg_u(&r);
		if (kind == 1 || kind == 2 || u < 0.35) {
			/* free (degenerate strings are free-free or fixed-free half the time) */
			if (e == 0 && pg_u(&r) < 0.5 && kind != 1)
				end->fixed = 1;
		} else if (u < 0.6) {
			end->fixed = 1;
		} else {
			end->stiffness = pg_u(&r) < 0.2 ? 0 : pg_log(&r, 1e2, 1e13);
			end->mass = pg_u(&r) < 0.5 ? 0 : pg_log(&r, 100, 5e4);
		}
	}
	if (!c->m.bit.axial.fixed && pg_u(&r) < 0.4)
		c->m.bit.mass = pg_log(&r, 50, 2e4);
	c->ref.top_fixed = c->m.top.axial.fixed;
	c->ref.kt = c->m.top.axial.stiffness;
	c->ref.mt = c->m.top.axial.mass;
	c->ref.bit_fixed = c->m.bit.axial.fixed;
	c->ref.kb = c->m.bit.axial.stiffness;
	c->ref.mb = c->m.bit.axial.mass + c->m.bit.mass;
}

/* The k-th (1-based) natural frequency of the reference: the mesh eigenvalue by bisection
 * of its exact count, then the exact root by bisection of the transfer-matrix function when
 * it changes sign within 1e-4 of it. *exact: 1 when refined on the exact function. */
static double ref_root(const pb_string *s, const pb_mesh *f, int k, double whi, int *exact)
{
	double lo = 0, hi = whi;
	*exact = 0;
	/* the rigid-body mode of a string held by nothing is exactly 0 (the mesh count cannot
	 * see -w^2 M below the round-off of K there) */
	if (k == 1 && !s->top_fixed && !s->bit_fixed && s->kt == 0 && s->kb == 0)
		return 0;
	while (pb_mesh_count(f, s, hi) < k)
		hi *= 2;
	for (int it = 0; it < 200 && hi - lo > 1e-13 * hi; it++) {
		double m = 0.5 * (lo + hi);
		if (pb_mesh_count(f, s, m) >= k)
			hi = m;
		else
			lo = m;
	}
	double w = 0.5 * (lo + hi);
	if (w < 1e-9 * whi)
		return 0;
	/* a window with one sign change of the exact function, where the mesh counts k - 1 and
	 * k at its ends (the neighbours are outside it): 1e-3 first, wider for near-rigid modes
	 * whose mesh value is least accurate */
	double a = 0, b = 0, fa = 0, fb = 0;
	int found = 0;
	for (double win = 1e-3; win < 0.2 && !found; win *= 10) {
		a = w * (1 - win);
		b = w * (1 + win);
		fa = pb_exact(s, a);
		fb = pb_exact(s, b);
		found = pb_mesh_count(f, s, a) == k - 1 && pb_mesh_count(f, s, b) == k && (fa < 0) != (fb < 0);
	}
	if (!found)
		return w;
	for (int it = 0; it < 200 && b - a > 1e-15 * b; it++) {
		double m = 0.5 * (a + b), fm = pb_exact(s, m);
		if ((fm < 0) == (fa < 0)) {
			a = m;
			fa = fm;
		} else
			b = m;
	}
	*exact = 1;
	return 0.5 * (a + b);
}

static int run_case(uint64_t seed)
{
	bar_case c;
	gen(&c, seed);
	int fails = 0;
	pg_rng r;
	pg_seed(&r, seed ^ 0xabcdefull);
	int modes = pg_int(&r, 1, 10);
	/* first pass: the first `modes`, to learn the scale */
	eng_modal_params p = {.modes = modes, .max_frequency = 0, .shape_points = pg_int(&r, 2, 5), .rtol = 1e-12};
	eng_modal_result *res = NULL;
	int st = eng_modal_bar(&c.m, ENG_FIELD_AXIAL, &p, NULL, &res);
	if (st) {
		CHECK(0, "seed %llu (%s): first %d modes: engine error %s", (unsigned long long)seed, c.what, modes,
		      eng_strerror(st));
		return 1;
	}
	double wtop = 2 * M_PI * res->modes[res->nmodes - 1].frequency_hz;
	double Ltot = eng_model_length(&c.m);
	double wscale = fmax(wtop, M_PI * c.cmin / Ltot);
	pb_mesh f;
	double h = fmin(50.0, 0.02 * c.cmin / (1.2 * wscale));
	if (pb_mesh_build(&c.ref, h, &f)) {
		CHECK(0, "seed %llu: out of memory", (unsigned long long)seed);
		eng_modal_result_free(res);
		return 1;
	}
	for (int k = 1; k <= res->nmodes; k++) {
		int exact;
		double want = ref_root(&c.ref, &f, k, wscale, &exact);
		double got = 2 * M_PI * res->modes[k - 1].frequency_hz;
		double tol = (exact ? 1e-8 : 1e-5) * want + 1e-7 * wscale; /* absolute part: rigid modes */
		if (!(fabs(got - want) <= tol)) {
			CHECK(0, "seed %llu (%s) mode %d: %.12g rad/s, reference %.12g (%s)", (unsigned long long)seed,
			      c.what, k, got, want, exact ? "exact" : "mesh");
			fails++;
		}
		const eng_mode *md = &res->modes[k - 1];
		double vmax = 0;
		for (int i = 0; i < md->npoints; i++)
			vmax = fmax(vmax, fabs(md->value[i]));
		if (!(vmax <= 1 + 1e-9)) {
			CHECK(0, "seed %llu mode %d: shape exceeds its peak normalisation (%g)", (unsigned long long)seed, k,
			      vmax);
			fails++;
		}
	}
	/* second pass: a band, its top on a natural frequency for the kind-4 strings */
	int kb = pg_int(&r, 1, res->nmodes);
	int exact;
	double wk = ref_root(&c.ref, &f, kb, wscale, &exact);
	int on_mode = seed % 6 == 4 && wk > 0;
	double band = on_mode ? wk : wk * (1 + 0.37 * pg_u(&r)) + 0.05 * wscale;
	eng_modal_result_free(res);
	res = NULL;
	p.modes = 30;
	p.max_frequency = band / (2 * M_PI);
	p.shape_points = pg_u(&r) < 0.5 ? 2 : 101;
	st = eng_modal_bar(&c.m, ENG_FIELD_AXIAL, &p, NULL, &res);
	if (st) {
		CHECK(0, "seed %llu (%s): band %.9g Hz: engine error %s", (unsigned long long)seed, c.what,
		      p.max_frequency, eng_strerror(st));
		pb_mesh_free(&f);
		return fails + 1;
	}
	int want = pb_mesh_count(&f, &c.ref, band);
	/* a top on a natural frequency (within the mesh's 1e-6 and a margin): the count
	 * strictly below it is either side's */
	int lo = pb_mesh_count(&f, &c.ref, band * (1 - 1e-4)), hi = pb_mesh_count(&f, &c.ref, band * (1 + 1e-4));
	if (lo == hi)
		lo = hi = want;
	if (!(res->count_below_max >= lo && res->count_below_max <= hi)) {
		CHECK(0, "seed %llu (%s): count below %.9g rad/s %d, reference %d..%d", (unsigned long long)seed, c.what,
		      band, res->count_below_max, lo, hi);
		fails++;
	}
	for (int k = 0; k < res->nmodes && p.shape_points == 101; k++) {
		double vmax = 0;
		for (int i = 0; i < 101; i++)
			vmax = fmax(vmax, fabs(res->modes[k].value[i]));
		/* the samples never exceed the exact peak; a uniform bar's 101 samples of a mode
		 * with at most 12 half waves reach cos(pi/2/8) of it */
		int uniform = seed % 6 == 1;
		if (!(vmax <= 1 + 1e-9 && (!uniform || vmax >= 0.98 || k >= 12))) {
			CHECK(0, "seed %llu mode %d: sampled peak %g of the exact peak", (unsigned long long)seed, k + 1, vmax);
			fails++;
		}
	}
	eng_modal_result_free(res);
	pb_mesh_free(&f);
	return fails;
}

/* The issue's cases, by name. */
static void test_issue_cases(void)
{
	eng_section s[2];
	double od = 5 * PG_IN, id = 2.8 * PG_IN;
	s[0] = (eng_section){.length = 300, .outer_diameter = od, .inner_diameter = id, .material = steel};
	eng_model m = {.nsections = 1, .sections = s};
	double c = sqrt(steel.youngs_modulus / steel.density);
	for (int modes = 1; modes <= 5; modes++) {
		s[0].length = 100;
		eng_modal_params p = {.modes = modes, .shape_points = 2};
		eng_modal_result *r = NULL;
		int st = eng_modal_bar(&m, ENG_FIELD_AXIAL, &p, NULL, &r);
		CHECK(!st && r->nmodes == modes, "100 m free-free, %d modes: %s", modes, eng_strerror(st));
		/* free-free: f_n = (n - 1) c / 2L */
		for (int k = 1; !st && k < modes; k++)
			CHECK_REL(r->modes[k].frequency_hz, k * c / 200, 1e-10, "100 m free-free closed form");
		eng_modal_result_free(r);
	}
	s[0].length = 100;
	s[1] = s[0];
	s[1].length = 200;
	m.nsections = 2;
	m.top.axial.fixed = 1;
	eng_modal_params p = {.modes = 6, .shape_points = 11};
	eng_modal_result *r = NULL;
	int st = eng_modal_bar(&m, ENG_FIELD_AXIAL, &p, NULL, &r);
	CHECK(!st, "100 m + 200 m of one pipe, fixed top: %s", eng_strerror(st));
	/* fixed-free 300 m: (2n-1) c / 1200; mode 2 sits on the 200 m piece's first pole */
	for (int k = 0; !st && k < 6; k++)
		CHECK_REL(r->modes[k].frequency_hz, (2 * k + 1) * c / 1200, 1e-10, "100 + 200 m fixed-free closed form");
	eng_modal_result_free(r);
}

int main(void)
{
	test_issue_cases();
	const char *e = getenv("PROPTEST_SEEDS");
	long n = e ? strtol(e, NULL, 10) : DEFAULT_SEEDS;
	if (n < 1)
		n = DEFAULT_SEEDS;
	int fails = 0;
	for (long s = 1; s <= n; s++)
		fails += run_case((uint64_t)s);
	CHECK(fails == 0, "axial property test: %ld seeded strings, %d failures", n, fails);
	return check_done();
}
