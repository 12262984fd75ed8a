/* tests/engine/test_bar.c: axial and torsional modal analysis by the IDSM against closed
 * forms, an independent transfer-matrix calculation, a fine-mesh FEM count, and Tables 3.2
 * and 3.3 of the thesis. Uses the engine as a plain C library. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bar.h"
#include "check.h"

static const eng_material steel = {210e9, 81e9, 7800, 0.3, 0.5};
#define IN 0.0254

static eng_section sec(double L, double od, double id)
{
	eng_section s = {.length = L, .outer_diameter = od, .inner_diameter = id, .material = steel};
	return s;
}

static eng_modal_result *modal(const eng_model *m, eng_field f, int modes, double fmax)
{
	eng_modal_params p = {.modes = modes, .max_frequency = fmax, .shape_points = 101, .rtol = 1e-12};
	eng_modal_result *r = NULL;
	int st = eng_modal_bar(m, f, &p, NULL, &r);
	if (st)
		printf("# eng_modal_bar: %s\n", eng_strerror(st));
	return r;
}

/* A uniform bar (OD 0.2286, ID 0.0711, 1137.4 m) cut into uneven sections: the condensation
 * must not change the exact answer. */
static void uniform_split(eng_section *s, int n, double L)
{
	static const double w[] = {0.137, 0.05, 0.21, 0.083, 0.19, 0.117, 0.213};
	double tot = 0;
	for (int i = 0; i < n; i++)
		tot += w[i % 7];
	for (int i = 0; i < n; i++)
		s[i] = sec(L * w[i % 7] / tot, 0.2286, 0.0711);
}

static double area(double od, double id) { return M_PI / 4 * (od * od - id * id); }

/* Roots of g(beta) = 0 on ((k-1) pi, k pi) style brackets by bisection: the reference. */
static double bisect(double (*g)(double, double), double p, double a, double b)
{
	double ga = g(a, p);
	for (int i = 0; i < 200; i++) {
		double m = 0.5 * (a + b), gm = g(m, p);
		if ((gm < 0) == (ga < 0)) {
			a = m;
			ga = gm;
		} else
			b = m;
	}
	return 0.5 * (a + b);
}

/* tip mass: beta tan beta = rho A L / M, written sin/cos to stay finite */
static double g_tipmass(double beta, double ratio) { return beta * sin(beta) - ratio * cos(beta); }
/* top spring: beta tan beta = K L / EA */
static double g_spring(double beta, double ratio) { return beta * sin(beta) - ratio * cos(beta); }

static void test_closed_forms(void)
{
	const double L = 1137.4, od = 0.2286, id = 0.0711;
	const double c = sqrt(steel.youngs_modulus / steel.density);
	const double A = area(od, id), EA = steel.youngs_modulus * A, mu = steel.density * A;
	eng_section s[7];
	uniform_split(s, 7, L);
	eng_model m = {.nsections = 7, .sections = s};

	/* fixed (top) - free (bit): f_n = (2n-1) c / 4L; modal mass rho A L / 2 (shape sin, max 1) */
	m.top.axial.fixed = 1;
	eng_modal_result *r = modal(&m, ENG_FIELD_AXIAL, 8, 0);
	CHECK(r && r->nmodes == 8, "fixed-free bar: 8 modes found");
	for (int n = 1; r && n <= r->nmodes; n++) {
		char name[80];
		snprintf(name, sizeof name, "fixed-free bar mode %d frequency", n);
		CHECK_REL(r->modes[n - 1].frequency_hz, (2 * n - 1) * c / (4 * L), 1e-8, name);
		snprintf(name, sizeof name, "fixed-free bar mode %d modal mass", n);
		CHECK_REL(r->modes[n - 1].modal_mass, mu * L / 2, 1e-8, name);
		snprintf(name, sizeof name, "fixed-free bar mode %d modal stiffness", n);
		double w = 2 * M_PI * r->modes[n - 1].frequency_hz;
		CHECK_REL(r->modes[n - 1].modal_stiffness, w * w * mu * L / 2, 1e-8, name);
		/* shape against sin((2n-1) pi x / 2L) at every sampled point */
		double err = 0;
		for (int i = 0; i < r->modes[n - 1].npoints; i++) {
			double x = r->modes[n - 1].at_m[i];
			double want = sin((2 * n - 1) * M_PI * x / (2 * L));
			if (n % 2 == 0)
				want = -want; /* normalisation makes the largest value +1: at the bit */
			want *= (n % 2 == 0) ? -1 : 1;
			err = fmax(err, fabs(fabs(r->modes[n - 1].value[i]) - fabs(want)));
		}
		snprintf(name, sizeof name, "fixed-free bar mode %d shape within 1e-8", n);
		CHECK(err < 1e-8, "%s (max error %.2e)", name, err);
	}
	eng_modal_result_free(r);

	/* free-free: a rigid-body mode at 0, then f_n = n c / 2L */
	m.top.axial.fixed = 0;
	r = modal(&m, ENG_FIELD_AXIAL, 6, 0);
	CHECK(r && r->nmodes == 6, "free-free bar: 6 modes");
	if (r) {
		CHECK_ABS(r->modes[0].frequency_hz, 0.0, 1e-12, "free-free bar rigid-body mode at 0 Hz");
		CHECK_REL(r->modes[0].modal_mass, mu * L, 1e-6, "free-free rigid-body modal mass = total mass");
		for (int n = 1; n < r->nmodes; n++) {
			char name[64];
			snprintf(name, sizeof name, "free-free bar mode %d", n);
			CHECK_REL(r->modes[n].frequency_hz, n * c / (2 * L), 1e-8, name);
		}
	}
	eng_modal_result_free(r);

	/* fixed top, tip mass M at the bit: beta tan beta = rho A L / M, beta = w L / c */
	double M = 4321.5;
	m.top.axial.fixed = 1;
	m.bit.mass = M;
	r = modal(&m, ENG_FIELD_AXIAL, 6, 0);
	CHECK(r && r->nmodes == 6, "tip-mass bar: 6 modes");
	for (int n = 1; r && n <= r->nmodes; n++) {
		double beta = bisect(g_tipmass, mu * L / M, (n - 1) * M_PI + 1e-12, (n - 0.5) * M_PI);
		char name[64];
		snprintf(name, sizeof name, "tip-mass bar mode %d (tan equation)", n);
		CHECK_REL(r->modes[n - 1].frequency_hz, beta * c / (2 * M_PI * L), 1e-8, name);
	}
	eng_modal_result_free(r);

	/* on a spring: free bit, top on a spring K to ground: beta tan beta = K L / EA */
	double K = 3.217e6;
	m.bit.mass = 0;
	m.top.axial = (eng_end1){.stiffness = K};
	r = modal(&m, ENG_FIELD_AXIAL, 6, 0);
	CHECK(r && r->nmodes == 6, "bar on a spring: 6 modes");
	for (int n = 1; r && n <= r->nmodes; n++) {
		double beta = bisect(g_spring, K * L / EA, (n - 1) * M_PI + 1e-12, (n - 0.5) * M_PI);
		char name[64];
		snprintf(name, sizeof name, "bar on a spring mode %d (tan equation)", n);
		CHECK_REL(r->modes[n - 1].frequency_hz, beta * c / (2 * M_PI * L), 1e-8, name);
	}
	eng_modal_result_free(r);

	/* torsion: fixed-free with G and polar J: f_n = (2n-1) c_t / 4L */
	double ct = sqrt(steel.shear_modulus / steel.density);
	m.top.axial = (eng_end1){0};
	m.top.torsional.fixed = 1;
	r = modal(&m, ENG_FIELD_TORSIONAL, 5, 0);
	CHECK(r && r->nmodes == 5, "torsional fixed-free: 5 modes");
	for (int n = 1; r && n <= r->nmodes; n++) {
		char name[64];
		snprintf(name, sizeof name, "torsional fixed-free mode %d", n);
		CHECK_REL(r->modes[n - 1].frequency_hz, (2 * n - 1) * ct / (4 * L), 1e-8, name);
	}
	eng_modal_result_free(r);
}

/* ---- Independent reference: transfer matrices (eq. 2.16-2.18) of the undamped string,
 * boundary residual F_bit(w) with u_top = 1, an entire function of w whose roots are the
 * natural frequencies (no poles, so a sign change brackets a root). ---------------------- */
typedef struct {
	const eng_model *m;
	int torsional;
} tm_ctx;

static double tm_residual(double w, const tm_ctx *t)
{
	const eng_model *m = t->m;
	const eng_end1 *top = t->torsional ? &m->top.torsional : &m->top.axial;
	double u = 1, F = (top->stiffness - w * w * top->mass) * u; /* tension below the hook */
	for (int i = 0; i < m->nsections; i++) {
		const eng_section *s = &m->sections[i];
		double ro = s->outer_diameter / 2, ri = s->inner_diameter / 2;
		double A = M_PI * (ro * ro - ri * ri), J = M_PI / 2 * (pow(ro, 4) - pow(ri, 4));
		double S = t->torsional ? s->material.shear_modulus * J : s->material.youngs_modulus * A;
		double mu = s->material.density * (t->torsional ? J : A);
		double k = w * sqrt(mu / S), kl = k * s->length;
		double u2 = u * cos(kl) + (k > 0 ? F * sin(kl) / (S * k) : F * s->length / S);
		double F2 = -S * k * u * sin(kl) + F * cos(kl);
		u = u2;
		F = F2;
	}
	return F; /* a free bit: zero force */
}

static double tm_root(const tm_ctx *t, double a, double b)
{
	double fa = tm_residual(a, t);
	for (int i = 0; i < 200; i++) {
		double mid = 0.5 * (a + b), fm = tm_residual(mid, t);
		if ((fm < 0) == (fa < 0)) {
			a = mid;
			fa = fm;
		} else
			b = mid;
	}
	return 0.5 * (a + b);
}

static void table31(eng_section *s)
{
	const double ro[7] = {6.0, 4.0, 2.5, 3.0, 4.0, 4.5, 5.5}, len[7] = {5, 5, 200, 200, 50, 40, 30};
	for (int i = 0; i < 7; i++)
		s[i] = sec(len[i], 2 * ro[i] * IN, 2 * 1.4 * IN);
}

static void test_thesis_tables(void)
{
	eng_section s[7];
	table31(s);
	eng_model m = {.nsections = 7, .sections = s};
	m.top.axial = (eng_end1){.mass = 23765, .stiffness = 1e7, .damping = 40000};
	m.top.torsional = (eng_end1){.mass = 2000, .stiffness = 400, .damping = 8000};

	/* Table 3.2, IDSM column; mode 5 is printed 17.446 but the exact value is 17.466
	 * (transposed digits, see tests/cases/axial-string-table-3-1.json). 0.1 % is the
	 * issue's tolerance; the printed values have 4-5 digits. */
	const double t32[7] = {1.194, 3.615, 7.293, 12.843, 17.466, 22.394, 26.701};
	eng_modal_result *r = modal(&m, ENG_FIELD_AXIAL, 7, 30);
	CHECK(r && r->nmodes == 7 && r->count_below_max == 7, "Table 3.1 axial: 7 modes below 30 Hz");
	tm_ctx ta = {&m, 0};
	for (int i = 0; r && i < r->nmodes; i++) {
		char name[80];
		snprintf(name, sizeof name, "Table 3.2 axial mode %d within 0.1 %%", i + 1);
		CHECK_REL(r->modes[i].frequency_hz, t32[i], 1e-3, name);
		/* the exact transfer-matrix root in a 1e-6 bracket around the IDSM value */
		double w = 2 * M_PI * r->modes[i].frequency_hz;
		double ref = tm_root(&ta, w * (1 - 1e-6), w * (1 + 1e-6));
		snprintf(name, sizeof name, "axial mode %d against the transfer-matrix root", i + 1);
		CHECK_REL(w, ref, 1e-9, name);
		CHECK((tm_residual(w * (1 - 1e-6), &ta) < 0) != (tm_residual(w * (1 + 1e-6), &ta) < 0),
		      "axial mode %d: transfer-matrix residual changes sign across it", i + 1);
	}
	eng_modal_result_free(r);

	/* Table 3.3: the thesis' IDSM column lies about 3 % below its own 40-element FEM from mode
	 * 2 up; an exact solution must lie below any conforming FEM. With G = 81 GPa, 7800 kg/m3 the
	 * exact values are just below the FEM column. Reference: the independent transfer-matrix
	 * roots, to 1e-6 relative (issue); we hold 1e-9. Check the bracketing too. */
	const double idsm33[7] = {0.0645, 0.715, 3.979, 7.615, 10.495, 13.287, 15.848};
	const double fem33[7] = {0.0645, 0.734, 4.097, 7.863, 10.859, 13.775, 16.555};
	r = modal(&m, ENG_FIELD_TORSIONAL, 7, 17);
	CHECK(r && r->nmodes == 7 && r->count_below_max == 7, "Table 3.1 torsional: 7 modes below 17 Hz");
	tm_ctx tt = {&m, 1};
	for (int i = 0; r && i < r->nmodes; i++) {
		double f = r->modes[i].frequency_hz, w = 2 * M_PI * f;
		double ref = tm_root(&tt, w * (1 - 1e-6), w * (1 + 1e-6));
		char name[80];
		snprintf(name, sizeof name, "torsional mode %d against the exact transfer-matrix root", i + 1);
		CHECK_REL(w, ref, 1e-9, name);
		CHECK((tm_residual(w * (1 - 1e-6), &tt) < 0) != (tm_residual(w * (1 + 1e-6), &tt) < 0),
		      "torsional mode %d: residual changes sign across it", i + 1);
		if (i == 0)
			CHECK_REL(f, idsm33[0], 2e-3, "torsional mode 1 = 0.0645 Hz (both columns)");
		else
			/* the FEM column is printed to 3-4 digits and modes 2-3 come out 0.05-0.1 %
			 * above it; from mode 4 up the exact values lie below it */
			CHECK(f <= fem33[i] * 1.001 && f >= idsm33[i] * 0.995,
			      "torsional mode %d = %.4f Hz lies between the thesis IDSM %.3f and FEM %.3f columns",
			      i + 1, f, idsm33[i], fem33[i]);
	}
	eng_modal_result_free(r);
}

/* ---- Fine-mesh FEM count (Sturm sequence of K - w^2 M, linear elements, consistent mass):
 * the number of eigenvalues below w. Independent of the engine. ------------------------ */
static int fem_count(const eng_model *m, double w, double h)
{
	/* tridiagonal K - w^2 M over all nodes; top on spring K + mass, bit mass */
	int neg = 0;
	double d_prev = 0, off_prev = 0;
	int first = 1;
	double diag_carry = m->top.axial.stiffness - w * w * m->top.axial.mass;
	for (int i = 0; i < m->nsections; i++) {
		const eng_section *s = &m->sections[i];
		double A = area(s->outer_diameter, s->inner_diameter);
		int ne = (int)ceil(s->length / h);
		double le = s->length / ne, k = s->material.youngs_modulus * A / le;
		double mm = s->material.density * A * le;
		double a = k - w * w * mm / 3, b = -k - w * w * mm / 6; /* element diag, off-diag */
		for (int e = 0; e < ne; e++) {
			/* node at the element's left end gets its last contribution: eliminate it */
			double dii = diag_carry + a;
			double pivot = first ? dii : dii - off_prev * off_prev / d_prev;
			if (pivot < 0)
				neg++;
			d_prev = pivot;
			off_prev = b;
			first = 0;
			diag_carry = a;
		}
	}
	double dii = diag_carry - w * w * m->bit.mass;
	double pivot = dii - off_prev * off_prev / d_prev;
	if (pivot < 0)
		neg++;
	return neg;
}

static void test_fifty_sections(void)
{
	/* 50 sections of varied size: collars, heavy-weight and drill pipe, 2.3 km */
	eng_section s[50];
	for (int i = 0; i < 50; i++) {
		double len = 9.1 + 97.3 * fabs(sin(1.7 * i + 0.4));
		double od = (i % 5 == 0) ? 0.2413 : (i % 3 == 0) ? 0.1651 : 0.127 + 0.01 * (i % 4);
		double id = od * (0.35 + 0.1 * (i % 3));
		s[i] = sec(len, od, id);
	}
	eng_model m = {.nsections = 50, .sections = s};
	m.top.axial = (eng_end1){.mass = 23765, .stiffness = 1e7};
	m.bit.mass = 1200;
	eng_modal_params p = {.modes = 200, .max_frequency = 100, .shape_points = 2, .rtol = 1e-10};
	eng_modal_result *r = NULL;
	int st = eng_modal_bar(&m, ENG_FIELD_AXIAL, &p, NULL, &r);
	CHECK(st == 0 && r, "50 sections: modal analysis to 100 Hz succeeds");
	if (!r)
		return;
	printf("# 50 sections: %d modes below 100 Hz\n", r->nmodes);
	CHECK(r->nmodes == r->count_below_max && !r->truncated, "50 sections: every counted mode refined");
	/* FEM h = 0.05 m: frequency error (kh)^2/24 < 2e-6 at 100 Hz, far below the spacing */
	const double h = 0.05;
	int nfem = fem_count(&m, 2 * M_PI * 100, h);
	CHECK(nfem == r->nmodes, "50 sections: FEM count below 100 Hz %d = IDSM count %d", nfem, r->nmodes);
	int bad = 0;
	for (int i = 0; i + 1 < r->nmodes; i++) {
		double mid = M_PI * (r->modes[i].frequency_hz + r->modes[i + 1].frequency_hz);
		if (fem_count(&m, mid, h) != i + 1)
			bad++;
	}
	CHECK(bad == 0, "50 sections: between every pair of consecutive IDSM modes the FEM counts exactly "
		       "the modes below (%d mismatches)", bad);
	eng_modal_result_free(r);
}

static void test_shock_sub_and_damping(void)
{
	/* A spring between two rigid masses: the 2-DOF closed form through a zero-length element */
	eng_section s[2];
	s[0] = sec(0.01, 0.2, 0.05);
	s[1] = sec(0.01, 0.2, 0.05);
	/* (almost) massless, very stiff bar; masses 1000 kg top (free) and 500 kg at the bit */
	eng_component c[2] = {
	    {.type = ENG_COMP_SHOCK_SUB, .at = 0.01, .stiffness = 2.5e6, .torsional_stiffness = INFINITY},
	    {.type = ENG_COMP_MASS, .at = 0, .mass = 1000},
	};
	eng_model m = {.nsections = 2, .sections = s, .ncomponents = 2, .components = c};
	m.bit.mass = 500;
	eng_modal_result *r = modal(&m, ENG_FIELD_AXIAL, 2, 0);
	double m1 = 1000 + steel.density * area(0.2, 0.05) * 0.01, m2 = 500 + steel.density * area(0.2, 0.05) * 0.01;
	double want = sqrt(2.5e6 * (m1 + m2) / (m1 * m2)) / (2 * M_PI);
	CHECK(r && r->nmodes == 2, "two masses on a shock sub: 2 modes");
	/* the bars are 1 cm of steel: stiff (1e11 N/m) and their mass is split exactly by the
	 * exact element, so the 2-DOF value holds to ~k_sub/k_bar = 3e-5 */
	if (r) {
		CHECK_ABS(r->modes[0].frequency_hz, 0, 1e-9, "two masses: rigid-body mode");
		CHECK_REL(r->modes[1].frequency_hz, want, 1e-4, "two masses on a shock sub: sqrt(k (m1+m2)/(m1 m2))");
	}
	eng_modal_result_free(r);

	/* Squire-Whitehouse damping (eq. 3.4-3.6) by hand at 10 Hz for section 3 of Table 3.1 */
	eng_model md = {.nsections = 1, .sections = s};
	eng_section one = sec(200, 5 * IN, 2.8 * IN);
	md.sections = &one;
	md.mud = (eng_mud){1, 1200, 0.02, 1};
	md.damping = (eng_damping){ENG_DAMP_SQUIRE_WHITEHOUSE, 0, 2};
	double w = 2 * M_PI * 10, ro = 2.5 * IN, ri = 1.4 * IN;
	double gr = M_PI * M_PI * 0.09 * ro * ro * 1200 * w * 2, gv = M_PI * (ri + ro) * sqrt(2 * w * 1200 * 0.02);
	CHECK_REL(eng_bar_damping(&md, &one, w), gr + gv, 1e-14, "Squire-Whitehouse damping eq. 3.4 + 3.5");
	CHECK(gv < 0.2 * gr, "viscous part small against radiation (thesis: negligible): %.3g vs %.3g", gv, gr);
}

/* Damped restrained matrix of a long section at high frequency stays finite (no overflow of
 * sin of a large complex argument) and matches the two-sided wave closed form. */
static void test_damped_long(void)
{
	eng_section one = sec(3000, 5 * IN, 2.8 * IN);
	eng_model m = {.nsections = 1, .sections = &one};
	m.top.axial.fixed = 1;
	m.damping = (eng_damping){ENG_DAMP_VISCOUS, 800, 0};
	eng_chain *ch = NULL;
	int st = eng_bar_chain_alloc(&m, ENG_FIELD_AXIAL, NULL, 0, NULL, 0, &ch, NULL);
	CHECK(st == 0, "damped chain builds");
	if (st)
		return;
	double A = area(one.outer_diameter, one.inner_diameter), EA = steel.youngs_modulus * A;
	for (int i = 0; i < 3; i++) {
		double w = 2 * M_PI * (50.0 + 700 * i);
		eng_cplx d;
		st = eng_chain_restrained(ch, w, 0, &d, NULL);
		eng_cplx k = csqrt((steel.density * A * w * w - I * w * 800) / EA);
		eng_cplx want = EA * k / ctan(k * 3000); /* fixed-free: D = EA k cot kL */
		int fin = isfinite(creal(d)) && isfinite(cimag(d));
		CHECK(st == 0 && fin && cabs(d - want) <= 1e-9 * cabs(want),
		      "damped 3 km section at %.0f Hz: D = EA k cot kL (rel %.2e)", w / (2 * M_PI),
		      cabs(d - want) / cabs(want));
	}
	eng_chain_free(ch);
}

/* Table 3.1 free at both ends: mode 1 is the rigid-body mode at 0 Hz with the whole mass
 * as modal mass (the shape is 1 everywhere); the count must not be confused by it. */
static void test_free_free_string(void)
{
	eng_section s[7];
	table31(s);
	eng_model m = {.nsections = 7, .sections = s};
	double total = 0;
	for (int i = 0; i < 7; i++)
		total += steel.density * area(s[i].outer_diameter, s[i].inner_diameter) * s[i].length;
	for (int f = 0; f < 2; f++) {
		eng_modal_result *r = modal(&m, f ? ENG_FIELD_TORSIONAL : ENG_FIELD_AXIAL, 5, 0);
		CHECK(r && r->nmodes == 5, "free-free Table 3.1 %s: 5 modes", f ? "torsional" : "axial");
		if (!r)
			continue;
		CHECK_ABS(r->modes[0].frequency_hz, 0, 0, "free-free string: rigid-body mode at exactly 0 Hz");
		if (!f)
			CHECK_REL(r->modes[0].modal_mass, total, 1e-6, "free-free string: rigid modal mass = total mass");
		CHECK(r->modes[1].frequency_hz > 0.5, "free-free string: mode 2 is elastic (%.4f Hz)",
		      r->modes[1].frequency_hz);
		eng_modal_result_free(r);
	}
}

int main(void)
{
	test_free_free_string();
	test_closed_forms();
	test_thesis_tables();
	test_fifty_sections();
	test_shock_sub_and_damping();
	test_damped_long();
	return check_done();
}
