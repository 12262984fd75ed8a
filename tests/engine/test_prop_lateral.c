/* tests/engine/test_prop_lateral.c: property test of the lateral modal analysis and of
 * buckling on seeded random BHAs against a fine-mesh Timoshenko FEM with an exact Sturm
 * count (lat_fem.h: negative pivots of the Bunch-Kaufman factorisation of K - w^2 M, or of
 * K(P) for buckling). PROPTEST_SEEDS=N runs N strings (make proptest).
 *
 * BHAs: 1-6 sections of 0.5-40 m in mixed units, collars and pipes, mud (added mass) or
 * none, every lateral end (free, pinned, clamped, guided, springs from 0 to very stiff),
 * rigid and elastic stabilizers at junctions, a bit mass, a WOB below the first buckling
 * load (checked on the FEM), and degenerate ones on purpose: one uniform section, one pipe
 * in equal spans between rigid stabilizers (multiple frequencies), symmetric strings, and
 * shape_points 2-5 (sample points that are all zero-displacement points). Any engine
 * error fails. Tolerance: the k-th engine root w_k must have the FEM count <= k-1 at
 * w_k (1 - 5e-3) and >= k at w_k (1 + 5e-3); the FEM mesh has at least 50 elements per
 * wavelength at the top of the band, where its h^2 error is below 1.5e-3 (Table 4.1's
 * FEM comparison in test_lateral shows the same mesh converging to 2e-5 after
 * extrapolation). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "lat_fem.h"
#include "lateral.h"
#include "prop_gen.h"

#define MAX_SEC 6
#define DEFAULT_SEEDS 24
#define EPS 5e-3
#define MAX_EL 300 /* FEM elements in all: a dense 600-dof count stays ~15 ms */

static const eng_material steel = {210e9, 80.8e9, 7850, 0.29, 0.833};

typedef struct {
	eng_section sec[MAX_SEC];
	eng_component comp[MAX_SEC];
	eng_model m;
	fem_chain fc;
	double mass_min, ei_max; /* for the mesh */
	char what[96];
} lat_case;

static void set_end(pg_rng *r, eng_end_lateral *e, int top, int kind)
{
	double u = pg_u(r);
	memset(e, 0, sizeof *e);
	if (kind == 1 && u < 0.3) {
		e->kind = ENG_LAT_FREE;
	} else if (u < 0.2) {
		e->kind = ENG_LAT_FREE;
	} else if (u < 0.45) {
		e->kind = ENG_LAT_PINNED;
	} else if (u < 0.65) {
		e->kind = ENG_LAT_CLAMPED;
	} else if (u < 0.8) {
		e->kind = ENG_LAT_GUIDED;
	} else {
		e->kind = ENG_LAT_SPRING;
		e->lateral_stiffness = pg_u(r) < 0.2 ? 0 : pg_log(r, 1e2, 1e11);
		e->rotational_stiffness = top && pg_u(r) < 0.7 ? pg_log(r, 1e2, 1e10) : 0;
	}
}

static void fem_end(const eng_end_lateral *e, int top, unsigned *fix, double *k, double *kr)
{
	*fix = 0;
	*k = 0;
	if (kr)
		*kr = 0;
	switch (e->kind) {
	case ENG_LAT_CLAMPED:
		*fix = 3;
		break;
	case ENG_LAT_PINNED:
		*fix = 1;
		break;
	case ENG_LAT_GUIDED:
		*fix = 2;
		break;
	case ENG_LAT_SPRING:
		*k = e->lateral_stiffness;
		if (kr && top)
			*kr = e->rotational_stiffness;
		break;
	default:
		break;
	}
}

static void gen(lat_case *c, uint64_t seed)
{
	pg_rng r;
	pg_seed(&r, seed * 7919 + 17);
	memset(c, 0, sizeof *c);
	int kind = (int)(seed % 4), n;
	double lens[MAX_SEC];
	int pipes[MAX_SEC], pipe = pg_int(&r, 3, PG_NPIPES - 1);
	switch (kind) {
	case 1:
		n = 1;
		lens[0] = pg_length(&r, 0.5, 40);
		snprintf(c->what, sizeof c->what, "uniform");
		break;
	case 2:
		n = pg_int(&r, 2, 4);
		lens[0] = pg_length(&r, 0.5, 12);
		for (int i = 1; i < n; i++)
			lens[i] = lens[0];
		snprintf(c->what, sizeof c->what, "%d equal spans", n);
		break;
	default:
		n = pg_int(&r, 1, MAX_SEC);
		for (int i = 0; i < n; i++)
			lens[i] = pg_length(&r, 0.5, 40);
		snprintf(c->what, sizeof c->what, "%d sections", n);
		break;
	}
	for (int i = 0; i < n; i++)
		pipes[i] = kind == 0 || kind == 3 ? pg_int(&r, 0, PG_NPIPES - 1) : pipe;
	if (kind == 3) {
		for (int i = 0; i < n / 2; i++) {
			lens[n - 1 - i] = lens[i];
			pipes[n - 1 - i] = pipes[i];
		}
		snprintf(c->what, sizeof c->what, "symmetric %d", n);
	}
	int mud = pg_u(&r) < 0.5;
	if (mud)
		c->m.mud = (eng_mud){.present = 1, .density = pg_log(&r, 1000, 2100), .viscosity = 0.02,
				     .added_mass_coefficient = pg_u(&r)};
	fem_chain *f = &c->fc;
	f->nseg = n;
	c->mass_min = INFINITY;
	double x = 0;
	int nc = 0;
	for (int i = 0; i < n; i++) {
		double od = pg_pipes[pipes[i]][0] * PG_IN, id = pg_pipes[pipes[i]][1] * PG_IN;
		c->sec[i] = (eng_section){.length = lens[i], .outer_diameter = od, .inner_diameter = id, .material = steel};
		double Ao = M_PI / 4 * od * od, Ai = M_PI / 4 * id * id, A = Ao - Ai;
		double I2 = M_PI / 64 * (od * od * od * od - id * id * id * id);
		fem_beam *b = &f->seg[i];
		*b = (fem_beam){.L = lens[i], .ei = steel.youngs_modulus * I2,
				.ks = steel.shear_coefficient * steel.shear_modulus * A,
				.mass = steel.density * A + (mud ? c->m.mud.density * (c->m.mud.added_mass_coefficient * Ao + Ai) : 0),
				.rot = steel.density * I2, .whirl = 1};
		c->mass_min = fmin(c->mass_min, b->mass);
		c->ei_max = fmax(c->ei_max, b->ei);
		x += lens[i];
		/* stabilizers at junctions: all rigid for the equal spans */
		if (i + 1 < n && (kind == 2 || pg_u(&r) < 0.5)) {
			eng_component *q = &c->comp[nc++];
			memset(q, 0, sizeof *q);
			q->type = ENG_COMP_STABILIZER;
			q->at = x;
			q->torsional_stiffness = INFINITY;
			q->stiffness = kind == 2 || pg_u(&r) < 0.5 ? INFINITY : pg_log(&r, 1e4, 1e10);
			f->spr_at[f->nspr] = x;
			f->spr_k[f->nspr++] = q->stiffness;
		}
	}
	c->m.nsections = n;
	c->m.sections = c->sec;
	c->m.ncomponents = nc;
	c->m.components = c->comp;
	set_end(&r, &c->m.top.lateral, 1, kind);
	set_end(&r, &c->m.bit.lateral, 0, kind);
	fem_end(&c->m.top.lateral, 1, &f->top_fix, &f->top_k, &f->top_kr);
	fem_end(&c->m.bit.lateral, 0, &f->bit_fix, &f->bit_k, NULL);
	if (pg_u(&r) < 0.4) {
		c->m.bit.mass = pg_log(&r, 10, 2000);
		f->bit_mass = c->m.bit.mass;
	}
}

/* Elements per section: at least 4, h below a 150th of the BHA and a 50th of the bending
 * wavelength at w (fewer elements when MAX_EL would be exceeded). */
static void mesh(lat_case *c, double w)
{
	fem_chain *f = &c->fc;
	double Ltot = 0;
	for (int i = 0; i < f->nseg; i++)
		Ltot += f->seg[i].L;
	double h = Ltot / 150;
	for (int i = 0; i < f->nseg; i++) {
		double k = pow(w * w * f->seg[i].mass / f->seg[i].ei, 0.25);
		if (k > 0)
			h = fmin(h, 2 * M_PI / k / 50);
	}
	int tot;
	for (;;) {
		tot = 0;
		for (int i = 0; i < f->nseg; i++) {
			f->nel[i] = (int)fmax(4, ceil(f->seg[i].L / h));
			tot += f->nel[i];
		}
		if (tot <= MAX_EL)
			break;
		h *= 1.1;
	}
}

static int fem_static_count(fem_chain *f, double P)
{
	double wob = f->wob;
	f->wob = P;
	int n = fem_chain_count(f, 0);
	f->wob = wob;
	return n;
}

static int run_case(uint64_t seed)
{
	lat_case c;
	gen(&c, seed);
	pg_rng r;
	pg_seed(&r, seed ^ 0x5eedull);
	int fails = 0, st;
	/* a WOB below buckling: half the first critical load the FEM sees (or none) */
	double wob = 0;
	fem_chain *f = &c.fc;
	mesh(&c, 0);
	int z0 = fem_static_count(f, 0), rigid = fem_chain_count(f, 1e-3) > 0;
	if (!rigid && z0 == 0 && pg_u(&r) < 0.6) {
		double lo = 0, hi = 1e4;
		while (fem_static_count(f, hi) == 0 && hi < 1e10)
			hi *= 4;
		for (int it = 0; it < 40; it++) {
			double m = 0.5 * (lo + hi);
			if (fem_static_count(f, m) == 0)
				lo = m;
			else
				hi = m;
		}
		wob = 0.5 * lo * pg_u(&r);
	}
	f->wob = wob;
	int modes = pg_int(&r, 1, 5), npts = pg_int(&r, 2, 5);
	eng_lateral_params p = {.modes = modes, .shape_points = npts, .wob = wob, .rtol = 1e-10};
	eng_modal_result *res = NULL;
	st = eng_modal_lateral(&c.m, &p, NULL, &res, NULL);
	if (st) {
		CHECK(0, "seed %llu (%s) lateral modes %d, shape_points %d, wob %g: engine error %s",
		      (unsigned long long)seed, c.what, modes, npts, wob, eng_strerror(st));
		return 1;
	}
	double wtop = 2 * M_PI * res->modes[res->nmodes - 1].frequency_hz;
	mesh(&c, wtop * 1.1);
	for (int k = 1; k <= res->nmodes; k++) {
		double w = 2 * M_PI * res->modes[k - 1].frequency_hz;
		int below, above;
		if (w == 0) {
			below = 0;
			above = fem_chain_count(f, 1e-3 * fmax(wtop, 1.0));
		} else {
			below = fem_chain_count(f, w * (1 - EPS));
			above = fem_chain_count(f, w * (1 + EPS));
		}
		if (!(below <= k - 1 && above >= k)) {
			CHECK(0, "seed %llu (%s) lateral mode %d at %.9g rad/s: FEM counts %d / %d either side",
			      (unsigned long long)seed, c.what, k, w, below, above);
			fails++;
		}
		double vmax = 0;
		for (int i = 0; i < npts; i++)
			vmax = fmax(vmax, fabs(res->modes[k - 1].value[i]));
		if (!(vmax <= 1 + 1e-9)) {
			CHECK(0, "seed %llu lateral mode %d: samples above the exact peak (%g)", (unsigned long long)seed, k,
			      vmax);
			fails++;
		}
	}
	eng_modal_result_free(res);
	/* buckling of the supported strings (no rigid-body mode), shape_points 2-4 */
	if (!rigid && z0 == 0) {
		eng_buckling_params bp = {.loads = pg_int(&r, 1, 2), .shape_points = pg_int(&r, 2, 4), .rtol = 1e-10};
		eng_buckling_result *br = NULL;
		st = eng_buckling(&c.m, &bp, NULL, &br);
		if (st) {
			CHECK(0, "seed %llu (%s) buckling, shape_points %d: engine error %s", (unsigned long long)seed,
			      c.what, bp.shape_points, eng_strerror(st));
			return fails + 1;
		}
		mesh(&c, 0);
		for (int k = 1; k <= br->nloads; k++) {
			double P = br->loads[k - 1].load_n;
			int below = fem_static_count(f, P * (1 - EPS)), above = fem_static_count(f, P * (1 + EPS));
			if (!(below <= k - 1 && above >= k)) {
				CHECK(0, "seed %llu (%s) critical load %d = %.9g N: FEM counts %d / %d",
				      (unsigned long long)seed, c.what, k, P, below, above);
				fails++;
			}
		}
		eng_buckling_result_free(br);
	}
	return fails;
}

/* The issue's case: pinned/pinned, rigid stabilizers at 10 m and 20 m, shape_points 4. */
static void test_issue_case(void)
{
	eng_section s[3];
	for (int i = 0; i < 3; i++)
		s[i] = (eng_section){.length = 10, .outer_diameter = 6.75 * PG_IN, .inner_diameter = 2.25 * PG_IN,
				     .material = steel};
	eng_component q[2];
	memset(q, 0, sizeof q);
	for (int i = 0; i < 2; i++) {
		q[i].type = ENG_COMP_STABILIZER;
		q[i].at = 10.0 * (i + 1);
		q[i].stiffness = INFINITY;
		q[i].torsional_stiffness = INFINITY;
	}
	eng_model m = {.nsections = 3, .sections = s, .ncomponents = 2, .components = q};
	m.top.lateral.kind = ENG_LAT_PINNED;
	m.bit.lateral.kind = ENG_LAT_PINNED;
	eng_lateral_params p = {.modes = 3, .shape_points = 4};
	eng_modal_result *r = NULL;
	int st = eng_modal_lateral(&m, &p, NULL, &r, NULL);
	CHECK(!st && r && r->nmodes == 3, "pinned/pinned, rigid stabilizers at 10 and 20 m, shape_points 4: %s",
	      eng_strerror(st));
	/* three equal pinned-pinned spans: a triple root; the samples are all nodes (0) */
	for (int k = 0; !st && k < 3; k++)
		CHECK(fabs(r->modes[k].value[1]) < 1e-9 && fabs(r->modes[k].value[2]) < 1e-9,
		      "mode %d: samples on the stabilizers are zero, normalised by the peak between", k + 1);
	eng_modal_result_free(r);
	eng_buckling_params bp = {.loads = 1, .shape_points = 2};
	eng_buckling_result *br = NULL;
	st = eng_buckling(&m, &bp, NULL, &br);
	CHECK(!st, "buckling of the same string with shape_points 2: %s", eng_strerror(st));
	eng_buckling_result_free(br);
}

int main(void)
{
	test_issue_case();
	const char *e = getenv("PROPTEST_SEEDS");
	long n = e ? strtol(e, NULL, 10) / 5 : DEFAULT_SEEDS; /* a BHA costs ~5 bar strings */
	if (n < 1)
		n = DEFAULT_SEEDS;
	int fails = 0;
	for (long s = 1; s <= n; s++)
		fails += run_case((uint64_t)s);
	CHECK(fails == 0, "lateral property test: %ld seeded BHAs, %d failures", n, fails);
	return check_done();
}
