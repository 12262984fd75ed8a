/* tests/engine/test_lateral.c: the lateral beam element (engine/beam.c) against closed forms
 * and a fine-mesh Timoshenko FEM, and the lateral modal analysis (engine/lateral.c) against
 * closed forms, a fine-mesh FEM count and the thesis' Table 4.1-4.4 BHA. */
#include "check.h"
#include "lat_fem.h"
#include "lateral.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* A drill collar 6.75 in x 2.8125 in (Table 4.1 sections 1-3), steel. */
static eng_beam collar(double L)
{
	double ro = 0.085725, ri = 0.071438, E = 210e9, G = 81e9, rho = 7800, kap = 0.5;
	double A = M_PI * (ro * ro - ri * ri), I2 = 0.25 * M_PI * (pow(ro, 4) - pow(ri, 4));
	eng_beam b = {.length = L,
		      .ei = E * I2,
		      .ks = kap * G * A,
		      .mass = rho * A,
		      .rot = rho * I2,
		      .whirl = 1,
		      .load_rate = 1.0};
	return b;
}

static fem_beam to_fem(const eng_beam *b)
{
	fem_beam f = {b->length, b->ei, b->ks, b->mass, b->rot, b->spin, b->load, b->curvature, b->whirl};
	return f;
}

static double max_abs4(const eng_cplx *D)
{
	double m = 0;
	for (int i = 0; i < 16; i++)
		m = fmax(m, cabs(D[i]));
	return m;
}

/* Largest |D_ij - F_ij| relative to max |F|, per unit row/column scaling by the length so
 * that force and moment entries compare on one footing. */
static double rel_diff(const eng_cplx *D, const double *F, double L)
{
	double sc[4] = {1, 1 / L, 1, 1 / L}, m = 0, d = 0;
	for (int j = 0; j < 4; j++)
		for (int i = 0; i < 4; i++) {
			double s = sc[i] * sc[j];
			m = fmax(m, fabs(F[i + 4 * j]) * s);
			d = fmax(d, cabs(D[i + 4 * j] - F[i + 4 * j]) * s);
		}
	return d / m;
}

/* FEM end dynamic stiffness, Richardson-extrapolated from n and 2n elements (h^2 error). */
static int fem_richardson(const eng_beam *b, int n, double om, double *F)
{
	fem_beam f = to_fem(b);
	double F1[16], F2[16];
	if (fem_end_dsm(&f, n, om, F1) || fem_end_dsm(&f, 2 * n, om, F2))
		return -1;
	for (int i = 0; i < 16; i++)
		F[i] = (4.0 * F2[i] - F1[i]) / 3.0;
	return 0;
}

static void test_static(void)
{
	/* omega -> 0, P = 0: the closed-form Timoshenko stiffness, Phi = 12 EI/(kGA L^2). */
	eng_beam b = collar(3.81);
	double L = b.length, Phi = 12 * b.ei / (b.ks * L * L), c = b.ei / (L * L * L * (1 + Phi));
	double K[16] = {12,  6 * L,  -12, 6 * L,  6 * L, (4 + Phi) * L * L, -6 * L, (2 - Phi) * L * L,
			-12, -6 * L, 12,  -6 * L, 6 * L, (2 - Phi) * L * L, -6 * L, (4 + Phi) * L * L};
	for (int i = 0; i < 16; i++)
		K[i] *= c;
	eng_cplx D[16];
	int j0 = -1;
	int st = eng_beam_dsm(&b, 1e-9, ENG_UNDAMPED, D, NULL, &j0);
	/* 1e-9 rad/s perturbs the statics by (omega/omega_1)^2 ~ 1e-20; rounding ~1e-13 */
	CHECK(st == 0 && rel_diff(D, K, L) < 1e-10 && j0 == 0,
	      "static Timoshenko stiffness (rel %.2e, j0 %d)", rel_diff(D, K, L), j0);
}

static void test_dynamic_vs_fem(const char *name, eng_beam b, double om, int n, double tol)
{
	eng_cplx D[16];
	double F[16];
	int j0 = -1;
	int st = eng_beam_dsm(&b, om, ENG_UNDAMPED, D, NULL, &j0);
	fem_beam f = to_fem(&b);
	int jf = fem_cc_count(&f, 2 * n, om);
	if (st || fem_richardson(&b, n, om, F)) {
		CHECK(0, "%s: status %d", name, st);
		return;
	}
	double r = rel_diff(D, F, b.length);
	CHECK(r < tol, "%s: DSM vs Richardson FEM (n=%d,%d) rel %.2e (tol %.0e)", name, n, 2 * n, r, tol);
	CHECK(j0 == jf, "%s: J0 %d equals the FEM clamped-clamped count %d", name, j0, jf);
	double asym = 0;
	for (int i = 0; i < 4; i++)
		for (int j = 0; j < 4; j++)
			asym = fmax(asym, cabs(D[i + 4 * j] - D[j + 4 * i]));
	CHECK(asym <= 1e-9 * max_abs4(D), "%s: D symmetric (%.2e)", name, asym / max_abs4(D));
}

static void test_derivative(void)
{
	eng_beam b = collar(10.67);
	b.load = 1.5e5;
	b.spin = 12.3;
	double om = 37.7, dh = 1e-4;
	eng_cplx D[16], dD[16], Dp[16], Dm[16];
	int st = eng_beam_dsm(&b, om, ENG_UNDAMPED, D, dD, NULL);
	st |= eng_beam_dsm(&b, om + dh, ENG_UNDAMPED, Dp, NULL, NULL);
	st |= eng_beam_dsm(&b, om - dh, ENG_UNDAMPED, Dm, NULL, NULL);
	double m = 0, d = 0;
	for (int i = 0; i < 16; i++) {
		double fd = creal(Dp[i] - Dm[i]) / (2 * dh);
		m = fmax(m, fabs(fd));
		d = fmax(d, fabs(fd - creal(dD[i])));
	}
	/* central difference error ~ dh^2 D'''/6 ~ 1e-8 relative; rounding eps/dh ~ 1e-12 */
	CHECK(st == 0 && d < 1e-6 * m, "dD/domega (complex step) vs central difference: %.2e", d / m);
}

static void test_long_element(void)
{
	/* 300 m of collar at 200 Hz: cosh(lambda L) ~ e^800 would overflow a transfer matrix.
	 * The doubled D must stay finite and equal the condensation of its two halves. */
	eng_beam b = collar(300.0), h = collar(150.0);
	double om = 2 * M_PI * 200;
	eng_cplx D[16], H[16];
	int j0 = -1, jh = -1;
	int st = eng_beam_dsm(&b, om, ENG_UNDAMPED, D, NULL, &j0);
	st |= eng_beam_dsm(&h, om, ENG_UNDAMPED, H, NULL, &jh);
	int fin = 1;
	for (int i = 0; i < 16; i++)
		fin &= isfinite(creal(D[i]));
	/* condense the middle node of two halves by hand */
	double C[4] = {creal(H[10] + H[0]), creal(H[11] + H[1]), creal(H[14] + H[4]), creal(H[15] + H[5])};
	double det = C[0] * C[3] - C[1] * C[2];
	double Ci[4] = {C[3] / det, -C[1] / det, -C[2] / det, C[0] / det};
	/* D11 of the whole = H11 - H12 C^-1 H21 */
	double err = 0, m = 0;
	for (int i = 0; i < 2; i++)
		for (int j = 0; j < 2; j++) {
			double s = creal(H[i + 4 * j]);
			for (int k = 0; k < 2; k++)
				for (int l = 0; l < 2; l++)
					s -= creal(H[i + 4 * (2 + k)]) * Ci[k + 2 * l] *
					     creal(H[(2 + l) + 4 * j]);
			err = fmax(err, fabs(s - creal(D[i + 4 * j])));
			m = fmax(m, fabs(s));
		}
	int negc = (det < 0) ? 1 : ((C[0] < 0) ? 2 : 0);
	CHECK(st == 0 && fin && err < 1e-8 * m, "300 m element at 200 Hz finite and consistent (%.2e)",
	      err / m);
	/* the count of the whole is twice the halves' plus the middle pivot's negatives */
	CHECK(j0 == 2 * jh + negc, "300 m element J0 %d = 2*%d + %d", j0, jh, negc);
}

static void test_transfer(void)
{
	/* the state transfer matrix and the DSM describe one element (eq. 2.16 / 2.19): with
	 * the state [w, psi, S, M] and end forces f1 = -F(0), f2 = F(L), D u = f for every
	 * end state T maps: check D [u0; uL] = [-F0; FL] on the four unit left states */
	eng_beam b = collar(3.81);
	b.load = 7.7e4;
	b.spin = 9.0;
	double om = 2 * M_PI * 7.0;
	eng_cplx T[16], D[16];
	int st = eng_beam_transfer(&b, om, b.length, T) | eng_beam_dsm(&b, om, ENG_UNDAMPED, D, NULL, NULL);
	double err = 0, sc = 0;
	for (int c = 0; c < 4 && !st; c++) {
		eng_cplx y0[4] = {0, 0, 0, 0}, yL[4], u[4], f[4];
		y0[c] = c < 2 ? 1e-3 : 1e3; /* a displacement or a force */
		for (int i = 0; i < 4; i++) {
			yL[i] = 0;
			for (int k = 0; k < 4; k++)
				yL[i] += T[i + 4 * k] * y0[k];
		}
		u[0] = y0[0];
		u[1] = y0[1];
		u[2] = yL[0];
		u[3] = yL[1];
		f[0] = -y0[2];
		f[1] = -y0[3];
		f[2] = yL[2];
		f[3] = yL[3];
		for (int i = 0; i < 4; i++) {
			eng_cplx s2 = 0;
			for (int k = 0; k < 4; k++)
				s2 += D[i + 4 * k] * u[k];
			err = fmax(err, cabs(s2 - f[i]));
			sc = fmax(sc, cabs(f[i]));
		}
	}
	CHECK(!st && err < 1e-9 * sc, "transfer matrix and DSM agree (eq. 2.19): %.1e", err / sc);
}

static void test_elements(void)
{
	test_transfer();
	test_static();
	eng_beam b = collar(19.812);
	/* FEM meshes: h = L/200 and L/400; the h^4 residual after Richardson is below 1e-5 */
	test_dynamic_vs_fem("planar 19.8 m at 30 Hz", b, 2 * M_PI * 30, 200, 3e-5);
	b.load = 2e5;
	test_dynamic_vs_fem("compressed 2e5 N at 12 Hz", b, 2 * M_PI * 12, 200, 3e-5);
	b.load = -8e5;
	test_dynamic_vs_fem("tension 8e5 N at 21 Hz", b, 2 * M_PI * 21, 200, 3e-5);
	b.load = 1e5;
	b.spin = 40.0;
	test_dynamic_vs_fem("rotating forward at 3 Hz (Omega < 2 spin)", b, 2 * M_PI * 3, 200, 3e-5);
	b.whirl = -1;
	test_dynamic_vs_fem("rotating backward at 17 Hz", b, 2 * M_PI * 17, 200, 3e-5);
	eng_beam cb = collar(10.67);
	cb.curvature = 1.0 / 18.3;
	cb.load = 1e5;
	test_dynamic_vs_fem("curved R = 18.3 m at 9 Hz", cb, 2 * M_PI * 9, 200, 3e-5);
	eng_beam sh = collar(1.2);
	test_dynamic_vs_fem("short stubby 1.2 m at 900 Hz (shear)", sh, 2 * M_PI * 900, 200, 3e-5);
	test_derivative();
	test_long_element();
}

/* ---- The BHA of Table 4.1 / Fig. 4.8 (tests/cases/lateral-bha-table-4-1.json) --------- */
static const double bha_len[5] = {3.81, 19.812, 10.67, 10.67, 6.238};
static const double bha_od[5] = {0.17145, 0.17145, 0.17145, 0.2032, 0.2032};
static const double bha_id = 0.142876;
static const double bha_stab[4] = {3.81, 23.622, 34.292, 44.962};
static eng_section bha_sec[5];
static eng_component bha_comp[4];

static eng_model bha_model(int mud)
{
	eng_material mat = {210e9, 81e9, 7800, 0.3, 0.5};
	for (int i = 0; i < 5; i++)
		bha_sec[i] = (eng_section){.length = bha_len[i],
					   .outer_diameter = bha_od[i],
					   .inner_diameter = bha_id,
					   .material = mat};
	for (int i = 0; i < 4; i++)
		bha_comp[i] =
		    (eng_component){.type = ENG_COMP_STABILIZER, .at = bha_stab[i], .stiffness = 1e6};
	eng_model m = {.nsections = 5, .sections = bha_sec, .ncomponents = 4, .components = bha_comp};
	m.top.lateral.kind = ENG_LAT_CLAMPED;
	m.bit.lateral.kind = ENG_LAT_FREE;
	if (mud) {
		m.mud.present = 1;
		m.mud.density = 1000;
		m.mud.added_mass_coefficient = 1.0;
	}
	return m;
}

/* The same BHA as an FEM chain with about `per_m` elements per metre. */
static fem_chain bha_fem(const eng_model *m, double wob, int distributed, double per_m)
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
	c.distributed = distributed;
	c.wob = wob;
	for (int k = 0; k < m->ncomponents; k++) {
		c.spr_at[c.nspr] = m->components[k].at;
		c.spr_k[c.nspr++] = m->components[k].stiffness;
	}
	c.top_fix = m->top.lateral.kind == ENG_LAT_CLAMPED ? 3u : 0u;
	return c;
}

/* Richardson-extrapolated FEM frequencies (Hz) of the BHA from meshes h and h/2. */
static int bha_fem_hz(const fem_chain *c1, int nev, double *hz)
{
	fem_chain c2 = *c1;
	for (int i = 0; i < c2.nseg; i++)
		c2.nel[i] *= 2;
	double w1[16], w2[16];
	if (fem_chain_frequencies(c1, nev, w1) || fem_chain_frequencies(&c2, nev, w2))
		return -1;
	for (int k = 0; k < nev; k++)
		hz[k] = (4 * w2[k] - w1[k]) / 3 / (2 * M_PI);
	return 0;
}

static int lateral_hz(const eng_model *m, double wob, eng_axial_load al, int curv, double fmax, int modes,
		      double *hz, int *count)
{
	eng_lateral_params p = {.modes = modes,
				.max_frequency = fmax,
				.shape_points = 41,
				.wob = wob,
				.axial_load = al,
				.rtol = 1e-12,
				.use_curvature = curv};
	eng_modal_result *r = NULL;
	int st = eng_modal_lateral(m, &p, NULL, &r, NULL);
	if (st)
		return st;
	for (int k = 0; k < r->nmodes; k++)
		hz[k] = r->modes[k].frequency_hz;
	if (count)
		*count = r->count_below_max;
	st = r->nmodes == modes || fmax > 0 ? 0 : -1;
	eng_modal_result_free(r);
	return st;
}

static void test_table_4_2(void)
{
	eng_model m = bha_model(0);
	double hz[6], fem[6];
	static const double thesis[6] = {1.836, 2.169, 3.994, 4.797, 5.302, 8.496};
	int st = lateral_hz(&m, 0, ENG_LOAD_UNIFORM, 0, 0, 6, hz, NULL);
	for (int k = 0; k < 6; k++)
		/* issue: Table 4.2 first row within 0.5 % (the thesis' own model is Timoshenko) */
		CHECK_REL(st ? NAN : hz[k], thesis[k], 5e-3, "Table 4.2 xi = 0 row");
	fem_chain c = bha_fem(&m, 0, 0, 4.0);
	/* h = 0.25 m and 0.125 m; after Richardson the h^4 residual is < 1e-6 at mode 6 */
	if (bha_fem_hz(&c, 6, fem))
		CHECK(0, "FEM failed");
	for (int k = 0; k < 6; k++)
		CHECK_REL(hz[k], fem[k], 2e-5, "Table 4.1 BHA vs fine-mesh Timoshenko FEM");
}

static void test_mud(void)
{
	eng_model m = bha_model(1);
	double hz[8], fem[6];
	int count = -1;
	int st = lateral_hz(&m, 0, ENG_LOAD_UNIFORM, 0, 4.1, 8, hz, &count);
	/* The thesis' Table 4.4 prints four modes below 4.1 Hz; the model has five. */
	CHECK(st == 0 && count == 5, "mud (water): %d modes below 4.1 Hz (thesis printed 4)", count);
	static const double case_fem[5] = {1.404, 1.847, 3.389, 3.685, 4.063};
	/* the case file's fine-mesh FEM is Euler-Bernoulli, printed to 4 digits: shear and
	 * rotary inertia lower these collars' frequencies by 0.05-0.15 %, so 0.3 % */
	for (int k = 0; k < 5 && k < count; k++)
		CHECK_REL(hz[k], case_fem[k], 3e-3, "mud: vs the case's fine-mesh FEM");
	fem_chain c = bha_fem(&m, 0, 0, 4.0);
	if (bha_fem_hz(&c, 5, fem))
		CHECK(0, "FEM failed");
	for (int k = 0; k < 5 && k < count; k++)
		CHECK_REL(hz[k], fem[k], 2e-5, "mud: vs fine-mesh Timoshenko FEM");
	static const double thesis[4] = {1.404, 1.855, 3.390, 4.065};
	/* the thesis' four are our modes 1, 2, 3 and 5: its search stepped over 3.68 Hz */
	int map[4] = {0, 1, 2, 4};
	/* 0.7 %: the thesis' mode 2 (1.855) is itself 0.45 % above the case's FEM (1.847) */
	for (int k = 0; k < 4; k++)
		CHECK_REL(hz[map[k]], thesis[k], 7e-3, "mud: Table 4.4 (modes 1, 2, 3, 5)");
}

static void test_wob(void)
{
	eng_model m = bha_model(0);
	double wob = 20000 * 9.80665, hz[6], fem[6];
	int st = lateral_hz(&m, wob, ENG_LOAD_UNIFORM, 0, 0, 6, hz, NULL);
	static const double case_fem[6] = {1.069, 1.394, 3.759, 4.087, 4.944, 8.104};
	static const double thesis[6] = {1.081, 1.435, 3.757, 4.085, 4.946, 8.179};
	for (int k = 0; k < 6; k++)
		CHECK_REL(st ? NAN : hz[k], case_fem[k], 3e-3, "WOB 20000 kgf: vs the case's FEM");
	fem_chain c = bha_fem(&m, wob, 0, 4.0);
	if (bha_fem_hz(&c, 6, fem))
		CHECK(0, "FEM failed");
	for (int k = 0; k < 6; k++)
		CHECK_REL(hz[k], fem[k], 2e-5, "WOB 20000 kgf: vs fine-mesh Timoshenko FEM");
	/* Where the thesis differs: its modes 1, 2 and 6 (Table 4.3) are 1.3 %, 3.0 % and 0.9 %
	 * above both our value and the independent FEM. Modes 1-2 are the most load-sensitive
	 * (they fall by 42 % and 36 % under this WOB), so a small difference in how the thesis
	 * applied the load shows there first: its 1.081 and 1.435 match uniform compressions of
	 * about 193 kN and 188 kN, not one load. Modes 3-5 agree within 0.2 %. */
	for (int k = 2; k < 5; k++)
		CHECK_REL(hz[k], thesis[k], 2e-3, "WOB 20000 kgf: Table 4.3 modes 3-5");
	for (int k = 0; k < 6; k += (k == 1 ? 4 : 1))
		CHECK(hz[k] < thesis[k] && hz[k] > thesis[k] * 0.965,
		      "WOB 20000 kgf: thesis mode %d %.3f Hz is %.1f %% above ours %.4f (see comment)", k + 1,
		      thesis[k], 100 * (thesis[k] / hz[k] - 1), hz[k]);
}

static void test_curvature(void)
{
	eng_model m = bha_model(0);
	m.curvature.present = 1;
	m.curvature.ratio = 0.4195;
	double hz[6], hw[6];
	int st = lateral_hz(&m, 0, ENG_LOAD_UNIFORM, 1, 0, 6, hz, NULL);
	st |= lateral_hz(&m, 20000 * 9.80665, ENG_LOAD_UNIFORM, 1, 0, 6, hw, NULL);
	static const double t42[6] = {1.758, 2.110, 3.934, 4.707, 5.256, 8.409};
	static const double t43[6] = {1.051, 1.415, 3.689, 4.023, 4.928, 8.102};
	/* Curvature R = L / (4 atan(2 xi)) = 18.3 m (arc of the BHA's length, eq. 4.17). Modes
	 * 1 and 3-6 agree with Table 4.2 within 0.5 %, and their drops from the straight BHA
	 * match the thesis' within 0.001 Hz at every xi (below): the same model. Mode 2 does
	 * not: the thesis lowers it by 2.7 % (flat up to xi = 0.088, then falling) while eq. 4.9
	 * (taken as an energy, lateral.h) raises it by 0.3 %. Appendix C gives the curved
	 * element only through its matrices [B], [L] (force definitions not stated), so what
	 * the thesis did differently for this one mode cannot be settled from the text; our
	 * element is checked against an FEM of the same energy above, and the chord-based
	 * reading of xi (R = 26 m) would put mode 1 2.1 % above the thesis. Mode 2: 3.5 %. */
	for (int k = 0; k < 6; k++) {
		if (k == 1)
			continue;
		CHECK_REL(st ? NAN : hz[k], t42[k], 5e-3, "curvature 0.4195: Table 4.2 (not mode 2)");
	}
	CHECK(!st && fabs(hz[1] / t42[1] - 1) < 0.035,
	      "curvature 0.4195: mode 2 %.4f Hz vs thesis %.3f (%.1f %%, see comment)", hz[1], t42[1],
	      100 * (hz[1] / t42[1] - 1));
	/* WOB and curvature (Table 4.3 last row): the WOB differences above carry over. */
	for (int k = 2; k < 5; k++)
		CHECK_REL(st ? NAN : hw[k], t43[k], 3e-3, "WOB + curvature: Table 4.3 modes 3-5");
	for (int k = 0; k < 6; k += (k == 1 ? 4 : 1))
		CHECK(!st && fabs(hw[k] / t43[k] - 1) < 0.02,
		      "WOB + curvature: mode %d %.4f Hz vs thesis %.3f (%.1f %%)", k + 1, hw[k], t43[k],
		      100 * (hw[k] / t43[k] - 1));
	/* The whole of Table 4.2: the change of each frequency from the straight BHA, against
	 * the printed change (3 decimals each, so +-1e-3 Hz, plus our 0.1-0.2 % offset of the
	 * straight values): 3e-3 Hz, for modes 1 and 3-6; mode 2 as explained above. */
	static const double xi[9] = {0.0437, 0.0882, 0.1340, 0.1820, 0.2332, 0.2887, 0.3501, 0.4195, 0.5000};
	static const double t42all[10][6] = {
	    {1.836, 2.169, 3.994, 4.797, 5.302, 8.496}, {1.835, 2.169, 3.993, 4.796, 5.302, 8.494},
	    {1.831, 2.169, 3.990, 4.792, 5.299, 8.490}, {1.825, 2.168, 3.985, 4.785, 5.296, 8.484},
	    {1.816, 2.158, 3.978, 4.775, 5.290, 8.474}, {1.805, 2.147, 3.970, 4.762, 5.284, 8.462},
	    {1.792, 2.132, 3.960, 4.746, 5.276, 8.447}, {1.776, 2.120, 3.948, 4.728, 5.266, 8.429},
	    {1.758, 2.110, 3.934, 4.707, 5.256, 8.409}, {1.739, 2.100, 3.920, 4.683, 5.245, 8.386}};
	double hstraight[6], worst = 0;
	eng_model ms = bha_model(0);
	int sts = lateral_hz(&ms, 0, ENG_LOAD_UNIFORM, 0, 0, 6, hstraight, NULL);
	for (int r = 0; r < 9 && !sts; r++) {
		eng_model mc = bha_model(0);
		mc.curvature.present = 1;
		mc.curvature.ratio = xi[r];
		double hc[6];
		sts |= lateral_hz(&mc, 0, ENG_LOAD_UNIFORM, 1, 0, 6, hc, NULL);
		for (int q = 0; q < 6 && !sts; q++) {
			if (q == 1)
				continue;
			double ours = hc[q] - hstraight[q], theirs = t42all[r + 1][q] - t42all[0][q];
			worst = fmax(worst, fabs(ours - theirs));
		}
	}
	CHECK(!sts && worst < 3e-3, "Table 4.2 all xi: frequency drops of modes 1, 3-6 match within %.4f Hz",
	      worst);
	/* the frequencies fall with curvature (Table 4.2), mode 1 by 4 % at 0.4195 */
	double h0[6];
	eng_model m0 = bha_model(0);
	lateral_hz(&m0, 0, ENG_LOAD_UNIFORM, 0, 0, 6, h0, NULL);
	CHECK(hz[0] < h0[0] && fabs((h0[0] - hz[0]) / h0[0] - 0.042) < 0.005,
	      "curvature lowers mode 1 by %.1f %% (thesis 4 %%)", 100 * (h0[0] - hz[0]) / h0[0]);
}

/* A hand-built chain of pure Euler-Bernoulli elements (no shear, no rotary inertia). */
static eng_chain *eb_chain(double L, int nel, const double *cuts, unsigned top, unsigned bit,
			   const eng_beam *proto)
{
	eng_chain *c = eng_chain_alloc(2, nel + 1);
	double x = 0;
	for (int i = 0; i <= nel; i++) {
		double xn = i == 0 ? 0 : (i == nel ? L : cuts[i - 1]);
		eng_chain_set_position(c, i, xn);
		if (i > 0) {
			eng_beam b = *proto;
			b.length = xn - x;
			eng_chain_set_element(c, i - 1, eng_beam_dsm, eng_beam_shape, &b, sizeof b);
		}
		x = xn;
	}
	eng_chain_fix(c, 0, top);
	eng_chain_fix(c, nel, bit);
	eng_chain_set_master(c, nel);
	return c;
}

static void test_closed_forms(void)
{
	/* slender steel rod: 40 m, EI from a 0.1 m tube; Euler-Bernoulli (ks = inf, rot = 0) */
	eng_beam b = collar(1.0);
	b.ks = INFINITY;
	b.rot = 0;
	double L = 40.0, c = sqrt(b.ei / b.mass) / (L * L);
	static const double cuts[6] = {3.1, 7.77, 15.2, 22.05, 29.3, 36.6};
	struct {
		const char *name;
		unsigned top, bit;
		double bl[4]; /* beta_n L */
	} cs[4] = {
	    {"clamped-free", 3u, 0u, {1.87510407, 4.69409113, 7.85475744, 10.99554073}},
	    {"pinned-pinned", 1u, 1u, {M_PI, 2 * M_PI, 3 * M_PI, 4 * M_PI}},
	    {"clamped-clamped", 3u, 3u, {4.73004074, 7.85320462, 10.99560784, 14.13716549}},
	    {"clamped-pinned", 3u, 1u, {3.92660231, 7.06858275, 10.21017612, 13.35176878}},
	};
	for (int k = 0; k < 4; k++)
		for (int one = 0; one < 2; one++) {
			eng_chain *ch = eb_chain(L, one ? 1 : 7, cuts, cs[k].top, cs[k].bit, &b);
			double w[4];
			int n = 0, below = 0;
			int st = eng_chain_roots(ch, 0, 4, 1e-13, NULL, w, &n, &below);
			for (int q = 0; q < 4; q++) {
				char name[96];
				snprintf(name, sizeof name, "EB %s (%s) mode %d = %.8f^2", cs[k].name,
					 one ? "one 40 m element" : "7 elements", q + 1, cs[k].bl[q]);
				/* roots to 1e-13, the closed-form beta L printed to 9 digits: 1e-8 */
				CHECK_REL(st || n < 4 ? NAN : w[q], cs[k].bl[q] * cs[k].bl[q] * c, 1e-8,
					  name);
			}
			eng_chain_free(ch);
		}
}

static void test_free_free(void)
{
	/* free-free: two rigid-body modes at 0 Hz, then beta L = 4.73004074, 7.85320462 (EB);
	 * the model-level analysis must not take the rigid modes for buckling */
	eng_beam b = collar(1.0);
	b.ks = INFINITY;
	b.rot = 0;
	double L = 40.0, c = sqrt(b.ei / b.mass) / (L * L);
	static const double cuts[6] = {3.1, 7.77, 15.2, 22.05, 29.3, 36.6};
	eng_chain *ch = eb_chain(L, 7, cuts, 0u, 0u, &b);
	double w[4];
	int n = 0, below = 0;
	int st = eng_chain_roots(ch, 0, 4, 1e-13, NULL, w, &n, &below);
	CHECK(!st && n == 4 && w[0] == 0 && w[1] == 0, "EB free-free: two rigid-body modes at 0");
	CHECK_REL(st || n < 4 ? NAN : w[2], 4.73004074 * 4.73004074 * c, 1e-8, "EB free-free mode 3");
	CHECK_REL(st || n < 4 ? NAN : w[3], 7.85320462 * 7.85320462 * c, 1e-8, "EB free-free mode 4");
	eng_chain_free(ch);
	eng_model m = bha_model(0);
	m.ncomponents = 0;
	m.top.lateral.kind = ENG_LAT_FREE;
	double hz[4];
	st = lateral_hz(&m, 0, ENG_LOAD_UNIFORM, 0, 0, 4, hz, NULL);
	CHECK(!st && hz[0] == 0 && hz[1] == 0 && hz[2] > 0,
	      "free-free BHA: modal analysis reports the two rigid-body modes at 0 Hz (st %d: %g %g %g)", st,
	      hz[0], hz[1], hz[2]);
}

static void test_ends_vs_fem(void)
{
	/* Fig. 4.7 variants on the Table 4.1 BHA with a distributed WOB, against the FEM */
	struct {
		const char *name;
		eng_end_lateral top, bit;
		unsigned tf, bf;
	} v[4] = {
	    {"guided top, pinned bit", {ENG_LAT_GUIDED, 0, 0}, {ENG_LAT_PINNED, 0, 0}, 2u, 1u},
	    {"spring top, spring bit", {ENG_LAT_SPRING, 4.3e5, 2.7e6}, {ENG_LAT_SPRING, 1.9e5, 0}, 0u, 0u},
	    {"pinned top, clamped bit", {ENG_LAT_PINNED, 0, 0}, {ENG_LAT_CLAMPED, 0, 0}, 1u, 3u},
	    {"clamped top, free bit, bit mass 120 kg", {ENG_LAT_CLAMPED, 0, 0}, {ENG_LAT_FREE, 0, 0}, 3u, 0u},
	};
	for (int k = 0; k < 4; k++) {
		eng_model m = bha_model(k == 3);
		m.top.lateral = v[k].top;
		m.bit.lateral = v[k].bit;
		if (k == 3)
			m.bit.mass = 120;
		double wob = 1.234e5, hz[6], fem[6];
		int st = lateral_hz(&m, wob, ENG_LOAD_DISTRIBUTED, 0, 0, 6, hz, NULL);
		fem_chain c = bha_fem(&m, wob, 1, 4.0);
		c.top_fix = v[k].tf;
		c.bit_fix = v[k].bf;
		if (v[k].top.kind == ENG_LAT_SPRING) {
			c.top_k = v[k].top.lateral_stiffness;
			c.top_kr = v[k].top.rotational_stiffness;
		}
		if (v[k].bit.kind == ENG_LAT_SPRING)
			c.bit_k = v[k].bit.lateral_stiffness;
		c.bit_mass = m.bit.mass;
		if (bha_fem_hz(&c, 6, fem))
			CHECK(0, "FEM failed");
		/* The engine takes P piecewise constant on sub-elements with a 0.5 % load step
		 * (midpoint values: O(step^2) ~ 1e-5 in frequency); the FEM takes it per element. */
		for (int q = 0; q < 6; q++) {
			char name[96];
			snprintf(name, sizeof name, "%s, distributed WOB: mode %d vs FEM", v[k].name, q + 1);
			CHECK_REL(st ? NAN : hz[q], fem[q], 1e-4, name);
		}
	}
}

static void test_masses_vs_fem(void)
{
	/* lumped masses (an MWD tool of 310 kg at 34.292 m, a 95 kg sub at 10.7442 m, a node
	 * of both FEM meshes) and a rigid stabilizer (fixed lateral displacement) at 23.622 m,
	 * against the FEM */
	eng_model m = bha_model(0);
	static eng_component comp2[6];
	for (int i = 0; i < 4; i++)
		comp2[i] = bha_comp[i];
	comp2[1].stiffness = INFINITY;
	comp2[4] = (eng_component){.type = ENG_COMP_MASS, .at = 34.292, .mass = 310};
	comp2[5] = (eng_component){.type = ENG_COMP_MASS, .at = 10.7442, .mass = 95};
	m.components = comp2;
	m.ncomponents = 6;
	double hz[6], fem[6];
	int st = lateral_hz(&m, 0, ENG_LOAD_UNIFORM, 0, 0, 6, hz, NULL);
	fem_chain c = bha_fem(&m, 0, 0, 4.0);
	c.nspr = 0;
	for (int k = 0; k < 4; k++)
		if (k != 1) {
			c.spr_at[c.nspr] = comp2[k].at;
			c.spr_k[c.nspr++] = comp2[k].stiffness;
		}
	c.spr_at[c.nspr] = comp2[1].at;
	c.spr_k[c.nspr++] = INFINITY; /* a fixed dof of the FEM */
	c.mass_at[c.nmass] = 34.292;
	c.mass_m[c.nmass++] = 310;
	c.mass_at[c.nmass] = 10.7442;
	c.mass_m[c.nmass++] = 95;
	if (bha_fem_hz(&c, 6, fem))
		CHECK(0, "FEM failed");
	for (int q = 0; q < 6; q++)
		CHECK_REL(st ? NAN : hz[q], fem[q], 2e-5, "lumped masses + rigid stabilizer vs FEM");
}

static void test_count_vs_fem(void)
{
	/* WW count of the engine chain against the negative eigenvalues of a fine-mesh FEM
	 * (h = 0.25 m: its roots sit within 0.5 % of the exact ones up to 60 Hz, where they
	 * are 5 % apart) at frequencies between roots, with mud and a WOB. */
	eng_model m = bha_model(1);
	eng_lateral_opts o = {.param = ENG_BEAM_FREQUENCY, .whirl = 1, .wob = 9.1e4};
	eng_chain *ch = NULL;
	int st = eng_lateral_chain_alloc(&m, &o, NULL, 0, NULL, 0, &ch, NULL);
	double w[40];
	int n = 0, below = 0;
	if (!st)
		st = eng_chain_roots(ch, 2 * M_PI * 60, 40, 1e-12, NULL, w, &n, &below);
	fem_chain c = bha_fem(&m, 9.1e4, 0, 4.0);
	int agree = !st && n > 20, tested = 0;
	for (int k = 0; k + 1 < n && agree; k += 3) {
		double mid = 0.5 * (w[k] + w[k + 1]);
		int J = -1, F = fem_chain_count(&c, mid);
		eng_chain_count(ch, mid, &J);
		agree = J == k + 1 && F == J;
		tested++;
		if (!agree)
			printf("# at %.4f Hz: engine %d fem %d want %d\n", mid / (2 * M_PI), J, F, k + 1);
	}
	CHECK(agree && tested > 5, "WW count = FEM count at %d frequencies up to 60 Hz (%d roots)", tested,
	      n);
	eng_chain_free(ch);
}

static void test_bit_reduction(void)
{
	/* eq. 4.15: D2 (bit force per bit displacement) vanishes at a natural frequency of the
	 * free-bit BHA and equals the FEM condensed to the bit displacement elsewhere. */
	eng_model m = bha_model(0);
	eng_lateral_opts o = {.param = ENG_BEAM_FREQUENCY, .whirl = 1};
	double hz[1];
	lateral_hz(&m, 0, ENG_LOAD_UNIFORM, 0, 0, 1, hz, NULL);
	eng_cplx D4[4], D2, D2r, D2s;
	int order = 0;
	int st = eng_lateral_bit_stiffness(&m, &o, 2 * M_PI * hz[0], ENG_UNDAMPED, D4, &order, &D2r);
	st |= eng_lateral_bit_stiffness(&m, &o, 2 * M_PI * 2.7, ENG_UNDAMPED, D4, &order, &D2);
	st |= eng_lateral_bit_stiffness(&m, &o, 1e-6, ENG_UNDAMPED, NULL, NULL, &D2s);
	CHECK(st == 0 && order == 2 && cabs(D2r) < 1e-7 * cabs(D2s),
	      "eq. 4.15: D2 at mode 1 is %.2e of the static bit stiffness", cabs(D2r) / cabs(D2s));
	/* FEM: K - w^2 M over the free dofs condensed onto the bit w (last-but-one dof) */
	double ref[2];
	for (int mesh = 0; mesh < 2; mesh++) {
		fem_chain c = bha_fem(&m, 0, 0, mesh ? 8.0 : 4.0);
		int N = 2 * fem_chain_nodes(&c);
		double *K = malloc(sizeof(double) * N * N), *M = malloc(sizeof(double) * N * N);
		double *G = malloc(sizeof(double) * N * N), *B = malloc(sizeof(double) * N);
		lapack_int *ip = malloc(sizeof(lapack_int) * N);
		fem_chain_assemble(&c, K, M, G);
		double w = 2 * M_PI * 2.7;
		for (int i = 0; i < N * N; i++)
			K[i] -= w * w * M[i];
		/* interior: dofs 2 .. N-1 except N-2 (bit w); clamped top removes 0, 1 */
		int ni = N - 3, bi = N - 2;
		double *Aii = malloc(sizeof(double) * (size_t)(ni > 0 ? ni * ni : 1));
		int map[4096];
		int q = 0;
		for (int g = 2; g < N; g++)
			if (g != bi)
				map[q++] = g;
		for (int j = 0; j < ni; j++) {
			for (int i = 0; i < ni; i++)
				Aii[i + ni * j] = K[map[i] + N * map[j]];
			B[j] = K[map[j] + N * bi];
		}
		LAPACKE_dgesv(LAPACK_COL_MAJOR, ni, 1, Aii, ni, ip, B, ni);
		double d = K[bi + N * bi];
		for (int j = 0; j < ni; j++)
			d -= K[bi + N * map[j]] * B[j];
		ref[mesh] = d;
		free(K);
		free(M);
		free(G);
		free(B);
		free(ip);
		free(Aii);
	}
	double fem = (4 * ref[1] - ref[0]) / 3;
	CHECK_REL(creal(D2), fem, 1e-5, "eq. 4.15: D2 at 2.7 Hz vs FEM condensed to the bit");
}

static void test_orbits(void)
{
	/* eq. 4.17 / Fig. 4.13 setting: spin 2 Hz, bit whirl 6 Hz forward, r = 1 mm */
	eng_model m = bha_model(0);
	double at[5] = {3.81, 23.622, 34.292, 44.962, 51.2};
	eng_orbit_params p = {
	    .rpm = 120, .whirl_hz = 6, .xc = 1e-3, .ys = 1e-3, .duration = 1.0, .nsamples = 101};
	eng_orbit_result *r = NULL;
	int st = eng_whirl_orbits(&m, &p, at, 5, NULL, &r);
	double err = 0;
	for (int i = 0; !st && i < r->nsamples; i++) {
		double t = r->time_s[i], w = 2 * M_PI * 6 * t;
		err = fmax(err,
			   hypot(r->orbits[4].x_m[i] - 1e-3 * cos(w), r->orbits[4].y_m[i] - 1e-3 * sin(w)));
	}
	CHECK(!st && err < 1e-15, "orbit at the bit is the prescribed circle (%.1e m)", err);
	eng_orbit_result_free(r);

	/* non-rotating, elliptical bit orbit: every point follows the bit's ellipse scaled by
	 * the planar transfer ratio R(x), checked against the FEM with the bit displacement
	 * imposed (Richardson, h = 0.25 / 0.125 m) */
	eng_orbit_params q = {.whirl_hz = 3.3,
			      .xc = 1.3e-3,
			      .xs = -0.4e-3,
			      .yc = 0.2e-3,
			      .ys = 0.7e-3,
			      .duration = 0.5,
			      .nsamples = 7,
			      .flags = ENG_UNDAMPED};
	st = eng_whirl_orbits(&m, &q, at, 4, NULL, &r);
	double ratio[2][4];
	for (int mesh = 0; mesh < 2; mesh++) {
		fem_chain c = bha_fem(&m, 0, 0, mesh ? 8.0 : 4.0);
		int N = 2 * fem_chain_nodes(&c), bi = N - 2, ni = N - 3;
		double *K = malloc(sizeof(double) * N * N), *M = malloc(sizeof(double) * N * N);
		double *G = malloc(sizeof(double) * N * N),
		       *A = malloc(sizeof(double) * (size_t)(ni > 0 ? ni * ni : 1));
		double *B = malloc(sizeof(double) * (size_t)(ni > 0 ? ni : 1));
		lapack_int *ip = malloc(sizeof(lapack_int) * (size_t)(ni > 0 ? ni : 1));
		int map[4096], nq = 0;
		fem_chain_assemble(&c, K, M, G);
		double w = 2 * M_PI * 3.3;
		for (int i = 0; i < N * N; i++)
			K[i] -= w * w * M[i];
		for (int g = 2; g < N; g++)
			if (g != bi)
				map[nq++] = g;
		for (int j = 0; j < ni; j++) {
			for (int i = 0; i < ni; i++)
				A[i + ni * j] = K[map[i] + N * map[j]];
			B[j] = -K[map[j] + N * bi];
		}
		LAPACKE_dgesv(LAPACK_COL_MAJOR, ni, 1, A, ni, ip, B, ni);
		for (int k = 0; k < 4; k++) {
			int node = (int)lround(at[k] * (mesh ? 8.0 : 4.0)); /* on the mesh */
			double x = 0;
			int nd = 0;
			for (int sgi = 0; sgi < c.nseg; sgi++)
				for (int e = 0; e < c.nel[sgi]; e++) {
					x += c.seg[sgi].L / c.nel[sgi];
					nd++;
					if (fabs(x - at[k]) < 1e-9)
						node = nd;
				}
			ratio[mesh][k] = B[2 * node - 2]; /* map: dof 2*node -> index 2*node-2 */
		}
		free(K);
		free(M);
		free(G);
		free(A);
		free(B);
		free(ip);
	}
	for (int k = 0; k < 4; k++) {
		double R = (4 * ratio[1][k] - ratio[0][k]) / 3, e2 = 0, sc = 0;
		for (int i = 0; !st && i < r->nsamples; i++) {
			double w = 2 * M_PI * 3.3 * r->time_s[i];
			double xb = 1.3e-3 * cos(w) - 0.4e-3 * sin(w), yb = 0.2e-3 * cos(w) + 0.7e-3 * sin(w);
			e2 = fmax(e2, hypot(r->orbits[k].x_m[i] - R * xb, r->orbits[k].y_m[i] - R * yb));
			sc = fmax(sc, fabs(R) * hypot(xb, yb));
		}
		int good = !st && e2 < 1e-5 * sc;
		double rel = sc > 0 ? e2 / sc : -1.0;
		CHECK(good, "elliptical bit orbit: stabilizer %d follows R(x) = %.4f of the FEM (%.1e)",
		      k + 1, R, rel);
	}
	eng_orbit_result_free(r);

	/* unbalance alone: a forward circle at the bit of radius U spin^2 / |D2(spin)| */
	eng_orbit_params u = {.rpm = 97, .unbalance = 0.1, .duration = 0.6, .nsamples = 13};
	double at1[1] = {51.2};
	st = eng_whirl_orbits(&m, &u, at1, 1, NULL, &r);
	double spin = 97 * 2 * M_PI / 60;
	eng_lateral_opts o = {.param = ENG_BEAM_FREQUENCY, .spin = spin, .whirl = 1};
	eng_cplx D2;
	st |= eng_lateral_bit_stiffness(&m, &o, spin, 0, NULL, NULL, &D2);
	eng_cplx Z = 0.1 * spin * spin / D2;
	double e3 = 0;
	for (int i = 0; !st && i < r->nsamples; i++) {
		eng_cplx z = Z * cexp(I * spin * r->time_s[i]);
		e3 = fmax(e3, hypot(r->orbits[0].x_m[i] - creal(z), r->orbits[0].y_m[i] - cimag(z)));
	}
	CHECK(!st && e3 < 1e-9 * cabs(Z), "unbalance: bit circle U w^2/D2 (radius %.3e m, %.1e)", cabs(Z),
	      e3 / cabs(Z));
	eng_orbit_result_free(r);
}

int main(void)
{
	test_orbits();
	test_closed_forms();
	test_free_free();
	test_ends_vs_fem();
	test_masses_vs_fem();
	test_count_vs_fem();
	test_bit_reduction();
	test_elements();
	test_table_4_2();
	test_mud();
	test_wob();
	test_curvature();
	return check_done();
}
