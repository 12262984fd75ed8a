/* tests/engine/test_fem3d.c: the 3D Timoshenko beam model (engine/fem3d.c): natural frequencies
 * of cantilevers against closed forms (Euler-Bernoulli) and against the exact Timoshenko
 * solution computed here from the differential equations; bars in axial and torsional
 * vibration; pinned ends and a rigid stabilizer; the banded eigensolver against a dense one. */
#include "check.h"
#include "fem3d.h"
#include "whirl_fem.h"
#include "lateral.h"

#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static eng_material steel(double G)
{
	eng_material m = {210e9, G, 7800, 0.3, 0.5};
	return m;
}

static eng_model one_section(eng_section *s, double L, double od, double id, double G, eng_lateral_bc top,
			     eng_lateral_bc bit)
{
	memset(s, 0, sizeof(*s));
	s->length = L;
	s->outer_diameter = od;
	s->inner_diameter = id;
	s->material = steel(G);
	eng_model m;
	memset(&m, 0, sizeof(m));
	m.nsections = 1;
	m.sections = s;
	m.top.lateral.kind = top;
	m.bit.lateral.kind = bit;
	return m;
}

/* Exact Timoshenko cantilever (clamped at 0, free at L): the determinant of the boundary
 * conditions on W = A1 cosh ax + A2 sinh ax + A3 cos bx + A4 sin bx,
 * Psi = c1 (A1 sinh + A2 cosh) + c2 (A3 sin - A4 cos), where a^2 and -b^2 are the roots in
 * lambda^2 of kGA EI l^4 + w^2 (kGA rI + rA EI) l^2 + rA w^2 (rI w^2 - kGA) = 0 (below the
 * second-spectrum cutoff w^2 < kGA / (rho I)). */
typedef struct {
	double EI, kGA, rA, rI, L;
} tim_beam;

static double tim_det(const tim_beam *t, double w)
{
	double A = t->kGA * t->EI, B = w * w * (t->kGA * t->rI + t->rA * t->EI);
	double C = t->rA * w * w * (t->rI * w * w - t->kGA);
	double disc = sqrt(B * B - 4 * A * C);
	double mu1 = (-B + disc) / (2 * A), mu2 = (-B - disc) / (2 * A);
	double a = sqrt(mu1), b = sqrt(-mu2), L = t->L;
	double c1 = (t->kGA * a * a + t->rA * w * w) / (t->kGA * a);
	double c2 = (t->rA * w * w - t->kGA * b * b) / (t->kGA * b);
	double ch = cosh(a * L), sh = sinh(a * L), co = cos(b * L), si = sin(b * L);
	/* rows: W(0), Psi(0), Psi'(L) (moment), W'(L) - Psi(L) (shear); columns A1..A4 */
	double M[16] = {1, 0, c1 * a * ch, a * sh - c1 * sh,  0, c1,  c1 * a * sh, a * ch - c1 * ch,
			1, 0, c2 * b * co, -b * si - c2 * si, 0, -c2, c2 * b * si, b * co + c2 * co};
	/* determinant by LU (dgetrf), column-major */
	lapack_int ipiv[4];
	if (LAPACKE_dgetrf(LAPACK_COL_MAJOR, 4, 4, M, 4, ipiv) < 0)
		return NAN;
	double det = 1;
	for (int i = 0; i < 4; i++)
		det *= M[i + 4 * i] * (ipiv[i] != i + 1 ? -1 : 1);
	return det;
}

/* The lowest nroot roots in rad/s by scanning and bisection. */
static int tim_roots(const tim_beam *t, double wmax, int nroot, double *roots)
{
	int k = 0;
	double dw = wmax / 20000, w0 = dw, d0 = tim_det(t, w0);
	for (double w1 = 2 * dw; w1 < wmax && k < nroot; w1 += dw) {
		double d1 = tim_det(t, w1);
		if (d0 * d1 < 0) {
			double lo = w1 - dw, hi = w1, dlo = d0;
			for (int it = 0; it < 100; it++) {
				double mid = 0.5 * (lo + hi), dm = tim_det(t, mid);
				if (dm * dlo <= 0)
					hi = mid;
				else {
					lo = mid;
					dlo = dm;
				}
			}
			roots[k++] = 0.5 * (lo + hi);
		}
		d0 = d1;
	}
	return k;
}

/* Dense M and K restricted to the free dofs, generalized eigenvalues ascending (Hz). */
static int dense_freqs(const eng_fem3d *f, double *hz, int *nfree)
{
	int n = eng_fem3d_ndof(f), m = 0;
	const unsigned char *fx = eng_fem3d_fixed(f);
	int *map = malloc(sizeof(int) * n);
	for (int i = 0; i < n; i++)
		if (!fx[i])
			map[m++] = i;
	double *K = malloc(sizeof(double) * m * m), *M = malloc(sizeof(double) * m * m);
	double *w = malloc(sizeof(double) * m);
	for (int j = 0; j < m; j++)
		for (int i = 0; i < m; i++) {
			K[i + m * j] = eng_band_get(eng_fem3d_stiffness(f), map[i], map[j]);
			M[i + m * j] = eng_band_get(eng_fem3d_mass(f), map[i], map[j]);
		}
	int info = LAPACKE_dsygv(LAPACK_COL_MAJOR, 1, 'N', 'U', m, K, m, M, m, w);
	for (int i = 0; i < m; i++)
		hz[i] = sqrt(fmax(w[i], 0)) / (2 * M_PI);
	*nfree = m;
	free(map);
	free(K);
	free(M);
	free(w);
	return info;
}

/* How many of the n values lie within rel of x, and the relative distance of the nearest. */
static int count_near(const double *v, int n, double x, double rel, double *nearest)
{
	int c = 0;
	*nearest = INFINITY;
	for (int i = 0; i < n; i++) {
		double d = fabs(v[i] - x) / x;
		if (d < *nearest)
			*nearest = d;
		c += d <= rel;
	}
	return c;
}

/* ---- gyroscopic moments: a spinning stubby cantilever against the exact IDSM ---------- */
static void gyroscopic_case(void)
{
	eng_section s;
	double L = 2.5, od = 0.2032, id = 0.0714, spin_hz = 50;
	eng_model m = one_section(&s, L, od, id, 81e9, ENG_LAT_CLAMPED, ENG_LAT_FREE);
	/* 20 elements: h^2 convergence leaves ~1e-4 at mode 2 (25 elements gave 7e-5 above) */
	eng_fem3d_opts o = {L / 20, 0, NULL, 0, 0, 2 * M_PI * spin_hz};
	eng_fem3d *f = NULL;
	CHECK(eng_fem3d_alloc(&m, &o, &f) == ENG_OK, "spinning cantilever model builds");
	/* first-order form [I 0; 0 M] y' = [0 I; -K -C] y on the free dofs, dense (dggev) */
	int n = eng_fem3d_ndof(f), nf = 0;
	const unsigned char *fx = eng_fem3d_fixed(f);
	int *map = malloc(sizeof(int) * n);
	for (int i = 0; i < n; i++)
		if (!fx[i])
			map[nf++] = i;
	int N = 2 * nf;
	double *A = calloc((size_t)N * N, sizeof(double)), *B = calloc((size_t)N * N, sizeof(double));
	double skew = 0;
	for (int j = 0; j < nf; j++) {
		A[j + N * (nf + j)] = 1;
		B[j + N * j] = 1;
		for (int i = 0; i < nf; i++) {
			A[nf + i + N * j] = -eng_band_get(eng_fem3d_stiffness(f), map[i], map[j]);
			A[nf + i + N * (nf + j)] = -eng_band_get(eng_fem3d_damping(f), map[i], map[j]);
			B[nf + i + N * (nf + j)] = eng_band_get(eng_fem3d_mass(f), map[i], map[j]);
			skew = fmax(skew, fabs(eng_band_get(eng_fem3d_damping(f), map[i], map[j]) +
					       eng_band_get(eng_fem3d_damping(f), map[j], map[i])));
		}
	}
	CHECK(skew == 0.0, "the gyroscopic matrix is skew-symmetric");
	double *ar = malloc(sizeof(double) * N), *ai = malloc(sizeof(double) * N),
	       *be = malloc(sizeof(double) * N);
	double *om = malloc(sizeof(double) * N);
	int info = LAPACKE_dggev(LAPACK_COL_MAJOR, 'N', 'N', N, A, N, B, N, ar, ai, be, NULL, 1, NULL, 1);
	int no = 0;
	for (int i = 0; i < N; i++)
		if (be[i] != 0 && ai[i] / be[i] > 1.0)
			om[no++] = ai[i] / be[i] / (2 * M_PI);
	CHECK(info == 0 && no > 8, "quadratic eigenproblem solved (%d whirl frequencies)", no);
	/* reference: the exact rotating Timoshenko shaft of engine/lateral.h (IDSM, complex
	 * coordinates), forward and backward chains */
	eng_lateral_params lp = {0};
	lp.modes = 4;
	lp.shape_points = 2;
	lp.rpm = 60 * spin_hz;
	eng_modal_result *mr = NULL;
	int *wh = NULL;
	int st = eng_modal_lateral(&m, &lp, NULL, &mr, &wh);
	CHECK(st == ENG_OK && mr && mr->nmodes == 4, "exact rotating cantilever frequencies (%s)",
	      eng_strerror(st));
	double hz0[2];
	int n0;
	eng_fem3d_bending_frequencies(f, -1, 0, 2, hz0, &n0);
	for (int k = 0; st == ENG_OK && k < mr->nmodes; k++) {
		double want = mr->modes[k].frequency_hz, near = INFINITY, got = NAN;
		for (int i = 0; i < no; i++)
			if (fabs(om[i] - want) < near) {
				near = fabs(om[i] - want);
				got = om[i];
			}
		char name[120];
		snprintf(name, sizeof(name), "3000 rpm: %s whirl mode %d vs exact rotating Timoshenko",
			 wh[k] > 0 ? "forward" : "backward", k / 2 + 1);
		/* the split from the non-rotating frequency is 0.3-1%: a missing or wrong-signed
		 * gyroscopic term fails the 3e-4 tolerance */
		CHECK_REL(got, want, 3e-4, name);
		double split = fabs(want - hz0[k / 2]) / hz0[k / 2];
		CHECK(split > 1e-3, "  (its split from the non-rotating %.3f Hz: %.2f%%)", hz0[k / 2],
		      100 * split);
	}
	eng_modal_result_free(mr);
	free(wh);
	free(map);
	free(A);
	free(B);
	free(ar);
	free(ai);
	free(be);
	free(om);
	eng_fem3d_free(f);
}

/* ---- whirl (sec. 6.4) ----------------------------------------------------------------- */

/* Receptance of the bit in the xz plane at angular frequency w (undamped, dense solve of
 * (K - w^2 M) x = e on the free ux, ry dofs): the independent check of the steady whirl. */
static double bit_receptance(const eng_fem3d *f, int node, double w)
{
	int nn = eng_fem3d_nnodes(f), m = 0, it = -1;
	const unsigned char *fx = eng_fem3d_fixed(f);
	int *map = malloc(sizeof(int) * 2 * nn);
	for (int i = 0; i < nn; i++)
		for (int k = 0; k < 2; k++) {
			int g = 6 * i + (k ? 4 : 0);
			if (!fx[g]) {
				if (i == node && k == 0)
					it = m;
				map[m++] = g;
			}
		}
	double *A = malloc(sizeof(double) * m * m), *b = calloc(m, sizeof(double));
	lapack_int *ip = malloc(sizeof(lapack_int) * m);
	for (int j = 0; j < m; j++)
		for (int i = 0; i < m; i++)
			A[i + m * j] = eng_band_get(eng_fem3d_stiffness(f), map[i], map[j]) -
				       w * w * eng_band_get(eng_fem3d_mass(f), map[i], map[j]);
	b[it] = 1;
	LAPACKE_dgesv(LAPACK_COL_MAJOR, m, 1, A, m, ip, b, m);
	double h = b[it];
	free(map);
	free(A);
	free(b);
	free(ip);
	return h;
}

static int nprogress;
static double last_progress;
static void on_progress(void *ctx, double fr)
{
	nprogress++;
	last_progress = fr;
}

/* One backward-whirl run at a side force F0 (N): regime, speed (rad/s) and radius (m). */
static int whirl_run(eng_whirl_fem_params *p, double F0, eng_whirl_fem_result *r)
{
	double keep = p->side_force_amplitude;
	p->side_force_amplitude = F0;
	int st = eng_whirl_fem_run(p, NULL, r);
	p->side_force_amplitude = keep;
	return st;
}

static void whirl_cases(void)
{
	/* A BHA in the spirit of Fig. 6.4-6.5 (its geometry is not in the text): 8 in x 2.8 in
	 * collars, clamped 6 m above a rigid stabilizer, 3 m overhang to the bit. The thesis'
	 * conditions: clearance 1 mm, wall 5e7 N/m, rotation 3 Hz, a 3000 N side force turning
	 * with the bit, mu_t 0.3 (synchronous forward whirl) against a larger mu_t (backward).
	 * Mesh: 1 m elements (10 nodes). The checks below compare the simulation with the same
	 * beam matrices (dense solves here), so the mesh only has to carry the first bending
	 * modes, which cubic Timoshenko elements do (the cantilever cases above); it keeps each
	 * backward-whirl run near one second of CPU. */
	eng_section s = {0};
	s.length = 9;
	s.outer_diameter = 0.2032;
	s.inner_diameter = 0.0714;
	eng_material mt = {210e9, 81e9, 7800, 0.3, 0.5};
	s.material = mt;
	eng_component st = {0};
	st.type = ENG_COMP_STABILIZER;
	st.at = 6;
	st.stiffness = INFINITY;
	eng_model m;
	memset(&m, 0, sizeof(m));
	m.nsections = 1;
	m.sections = &s;
	m.ncomponents = 1;
	m.components = &st;
	m.top.lateral.kind = ENG_LAT_CLAMPED;
	m.bit.lateral.kind = ENG_LAT_FREE;
	double om = 2 * M_PI * 3, Rd = 0.1, ke = 5e7, dR = 1e-3, F0 = 3000;
	eng_whirl_fem_params p = {0};
	p.model = &m;
	p.max_element_length = 1.0;
	p.rotation_speed = om;
	p.contact_at = NAN;
	p.clearance = dR;
	p.wall_stiffness = ke;
	p.exponent = 1;
	p.disk_radius = Rd;
	p.side_force_amplitude = F0;
	p.side_force_frequency = om;
	p.rayleigh_stiffness = 3e-4; /* 0.9% of critical at the first mode */
	p.hht_alpha = 0.1;
	p.tolerance = 1e-3;
	/* forward whirl settles within 3 s (the window is the last quarter); backward whirl sets
	 * in within half a second and its runs cost ~12000 steps per simulated second, so they
	 * stop at 2.5 s (window 1.9 .. 2.5 s, 30 whirl turns) */
	const double T_forward = 4.0, T_backward = 2.5;
	p.duration = T_forward;
	p.output_points = 1001;

	/* below the critical friction: synchronous forward whirl in contact (Fig. 6.7a, 6.8a) */
	p.friction = 0.3;
	eng_whirl_fem_result fw;
	int r1 = eng_whirl_fem_run(&p, NULL, &fw);
	CHECK(r1 == ENG_OK, "whirl mu 0.3 runs (%s)", eng_strerror(r1));
	eng_whirl_simulation *a = &fw.simulation;
	CHECK(a->regime == ENG_WHIRL_FORWARD_SYNCHRONOUS && a->steady && a->contact,
	      "mu 0.3: synchronous forward whirl in contact (regime %s, %.3f Hz)",
	      eng_whirl_regime_name(a->regime), a->whirl_speed / (2 * M_PI));
	/* the thesis: r = 1.1 mm just beyond the 1 mm clearance; here the wall's compliance
	 * under ~3000 N gives dR + F/(k_e) ~ 1.06 mm at most */
	CHECK(a->whirl_radius > dR && a->whirl_radius < 1.1 * dR,
	      "mu 0.3: whirl radius just beyond the clearance (%.4f mm)", 1e3 * a->whirl_radius);

	/* above it: backward whirl (Fig. 6.6, 6.7c) */
	p.friction = 0.6;
	p.duration = T_backward;
	eng_control ctl = {NULL, 0, on_progress, NULL};
	eng_whirl_fem_result bw;
	int r2 = eng_whirl_fem_run(&p, &ctl, &bw);
	CHECK(r2 == ENG_OK, "whirl mu 0.6 runs (%s)", eng_strerror(r2));
	eng_whirl_simulation *b = &bw.simulation;
	double W = b->whirl_speed, r = b->whirl_radius;
	CHECK(b->regime == ENG_WHIRL_BACKWARD && b->steady && b->contact && b->contact_fraction == 1.0,
	      "mu 0.6: steady backward whirl, always in contact (regime %s, %.3f Hz, %.3f mm)",
	      eng_whirl_regime_name(b->regime), W / (2 * M_PI), 1e3 * r);
	CHECK(r > 3 * a->whirl_radius,
	      "backward whirl radius much larger than forward (%.2f vs %.2f mm; thesis 4.2 vs 1.1)", 1e3 * r,
	      1e3 * a->whirl_radius);
	/* eq. 6.55: rolling without slip, Omega = -R_d omega / r; the residual slip of the
	 * regularised friction (< eps = 1e-3 m/s against R_d omega = 1.9 m/s) is 0.05%, but the
	 * orbit ripples by +-10% about its mean radius, and the mean of 1/r then exceeds
	 * 1/mean(r) by ~1% (Jensen): tolerance 3% */
	CHECK_REL(W, -Rd * om / r, 0.03, "backward whirl rolls without slip (eq. 6.55, 3%)");
	/* the steady rolling orbit of this FEM, undamped and circular: the wall pushes the bit
	 * with k_e (r - dR) and the BHA answers with its dynamic stiffness D(|Omega|) = 1/H at
	 * the bit, so r (k_e + D) = k_e dR; with rolling, r = R_d omega / |Omega|:
	 *     R_d omega (k_e + D(|Omega|)) = k_e dR |Omega|.
	 * Its roots, found here from a dense solve of the same matrices, are the possible
	 * backward whirls. The simulation must sit on one. */
	eng_fem3d_opts fo = {p.max_element_length, 0, NULL, 0, 0, 0};
	eng_fem3d *f = NULL;
	eng_fem3d_alloc(&m, &fo, &f);
	int bit = eng_fem3d_nnodes(f) - 1;
	double best = INFINITY, best_w = NAN, prev = NAN, prevD = NAN;
	for (double fz = 1.0; fz < 200.0; fz += 0.05) {
		double w = 2 * M_PI * fz, D = 1.0 / bit_receptance(f, bit, w);
		double g = Rd * om * (ke + D) - ke * dR * w;
		/* a sign change through a pole of D is not a root: keep those with D < 0 */
		if (g * prev < 0 && D < 0 && prevD < 0) {
			double lo = w - 2 * M_PI * 0.05, hi = w, glo = prev;
			for (int it = 0; it < 60; it++) {
				double mid = 0.5 * (lo + hi), Dm = 1.0 / bit_receptance(f, bit, mid);
				double gm = Rd * om * (ke + Dm) - ke * dR * mid;
				if (gm * glo <= 0)
					hi = mid;
				else {
					lo = mid;
					glo = gm;
				}
			}
			double root = 0.5 * (lo + hi);
			if (fabs(root - fabs(W)) < best) {
				best = fabs(root - fabs(W));
				best_w = root;
			}
		}
		prev = g;
		prevD = D;
	}
	/* the balance is that of an undamped circular orbit; the simulation carries Rayleigh
	 * damping (4.7% of critical at 50 Hz) and the +-10% ripple: 5% */
	CHECK_REL(fabs(W), best_w, 0.05, "backward whirl speed on a root of the rolling balance");
	CHECK_REL(r, Rd * om / best_w, 0.05, "backward whirl radius on the same root");
	/* Where the whirl sits among the bending frequencies (sec. 6.4.2(e), 6.5(3): "near to but
	 * greater than the first bending eigenfrequency of the BHA in contact"). The balance
	 * above decides it. In contact r > dR, so k_e / (k_e + D) > 1: -k_e < D(|Omega|) < 0.
	 * The driving-point receptance H rises with frequency between its poles, so D = 1/H
	 * falls from 0 (at a free bending frequency f_k, where H is infinite) to -infinity (at
	 * the next antiresonance), and passes -k_e exactly at a natural frequency f_c of the BHA
	 * with the wall spring k_e at the bit (D + k_e = 0). Hence f_k < |Omega| < f_c: above a
	 * free bending frequency and just BELOW the in-contact frequency f_c that belongs to it
	 * (just below because r >> dR needs k_e + D small). So "greater than the bending
	 * frequency in contact" cannot hold for that matching mode; what holds literally is that
	 * the whirl exceeds the FIRST in-contact frequency when it pairs with a higher mode, as
	 * here (it pairs with the second in-contact mode). Checked: |Omega| above the first free
	 * and the first in-contact frequency, and within 3% of an in-contact frequency f_c with
	 * a free one below it in (f_k, f_c) (the damping and the ripple move it by ~1%, to
	 * either side of f_c). */
	double hzc[4], hzf[4];
	int nfc, nff;
	eng_fem3d_bending_frequencies(f, bit, ke, 4, hzc, &nfc);
	eng_fem3d_bending_frequencies(f, -1, 0, 4, hzf, &nff);
	double Whz = fabs(W) / (2 * M_PI), near = INFINITY, fc = NAN, fk = NAN;
	for (int i = 0; i < nfc; i++)
		if (fabs(Whz - hzc[i]) / hzc[i] < near) {
			near = fabs(Whz - hzc[i]) / hzc[i];
			fc = hzc[i];
		}
	for (int i = 0; i < nff; i++)
		if (hzf[i] < fc)
			fk = hzf[i]; /* the free frequency just below f_c */
	CHECK(Whz > bw.bending_hz_free && Whz > bw.bending_hz_contact,
	      "|Omega| %.2f Hz above the first bending frequency free (%.2f Hz) and in contact (%.2f Hz)", Whz,
	      bw.bending_hz_free, bw.bending_hz_contact);
	CHECK(near < 0.03 && Whz > fk,
	      "|Omega| %.2f Hz within %.1f%% of the in-contact frequency %.2f Hz it belongs to, above the "
	      "free %.2f Hz below it (free %.2f %.2f %.2f, in contact %.2f %.2f %.2f Hz)",
	      Whz, 100 * near, fc, fk, hzf[0], hzf[1], hzf[2], hzc[0], hzc[1], hzc[2]);
	CHECK(best_w / (2 * M_PI) > fk && best_w / (2 * M_PI) < fc,
	      "the rolling balance's root %.2f Hz lies in (f_k, f_c) = (%.2f, %.2f) Hz", best_w / (2 * M_PI), fk,
	      fc);
	CHECK_REL(bw.bending_hz_contact, hzc[0], 1e-12, "result's first bending frequency in contact");
	eng_fem3d_free(f);
	/* the contact force history and the stored series */
	int pos = 1;
	for (int i = 0; i < b->nsamples; i++)
		if (b->time[i] >= b->window_start)
			pos &= bw.normal_force[i] > 0 && bw.friction_force[i] > 0;
	CHECK(b->nsamples == 1001 && fabs(b->time[1000] - T_backward) < 1e-12 && pos,
	      "1001 samples to t = %.1f s; normal and friction forces positive over the window", T_backward);
	CHECK(nprogress > 10 && last_progress == 1.0, "progress reported (%d calls, last %.3f)", nprogress,
	      last_progress);

	/* sec. 6.4.2(a): once initiated, the backward whirl does not depend on the friction */
	p.friction = 0.8;
	eng_whirl_fem_result b8;
	int r3 = eng_whirl_fem_run(&p, NULL, &b8);
	/* the stronger friction couples the side force's forward turn more: the orbit ripples
	 * by +-18% instead of +-10% and its window halves differ by ~1% (so the steady flag may
	 * drop); speed and radius agree with mu 0.6 to 3% */
	CHECK(r3 == ENG_OK && b8.simulation.whirl_speed < 0 &&
		  fabs(b8.simulation.whirl_speed - W) <= 0.03 * fabs(W) &&
		  fabs(b8.simulation.whirl_radius - r) <= 0.03 * r,
	      "mu 0.8: the same backward whirl as mu 0.6 (%.3f Hz, %.3f mm)",
	      b8.simulation.whirl_speed / (2 * M_PI), 1e3 * b8.simulation.whirl_radius);
	eng_whirl_fem_result_free(&b8);
	p.friction = 0.6;

	/* sec. 6.4.2(b), 6.5(1): once contact is kept, the side force does not matter. Half and
	 * twice the 3000 N: each run is steady (its window halves agree within 1%), so two
	 * runs on the same orbit agree to about that; tolerance 2% on speed and radius (the
	 * thesis: "almost the same speed and the same radius") */
	const double Fs[2] = {0.5 * F0, 2 * F0};
	for (int k = 0; k < 2; k++) {
		eng_whirl_fem_result bf;
		int rf = whirl_run(&p, Fs[k], &bf);
		const eng_whirl_simulation *c = &bf.simulation;
		CHECK(rf == ENG_OK && c->regime == ENG_WHIRL_BACKWARD && c->contact_fraction == 1.0,
		      "side force %.0f N: backward whirl, always in contact (%s)", Fs[k],
		      eng_whirl_regime_name(c->regime));
		char name[96];
		snprintf(name, sizeof name, "side force %.0f N: whirl speed as with %.0f N (2%%)", Fs[k], F0);
		CHECK_REL(c->whirl_speed, W, 0.02, name);
		snprintf(name, sizeof name, "side force %.0f N: whirl radius as with %.0f N (2%%)", Fs[k], F0);
		CHECK_REL(c->whirl_radius, r, 0.02, name);
		eng_whirl_fem_result_free(&bf);
	}

	/* sec. 6.4.2(d): a critical wall stiffness; below it no backward whirl (soft formation),
	 * and a softer wall that still whirls backward does so more slowly */
	p.wall_stiffness = 1e4;
	p.duration = T_forward;
	eng_whirl_fem_result soft;
	int r4 = eng_whirl_fem_run(&p, NULL, &soft);
	CHECK(r4 == ENG_OK && soft.simulation.regime != ENG_WHIRL_BACKWARD && soft.simulation.whirl_speed > 0,
	      "k_e 1e4 N/m, mu 0.6: forward whirl (%s, %.3f Hz)",
	      eng_whirl_regime_name(soft.simulation.regime), soft.simulation.whirl_speed / (2 * M_PI));
	eng_whirl_fem_result_free(&soft);
	p.wall_stiffness = 1e6;
	p.duration = T_backward;
	int r5 = eng_whirl_fem_run(&p, NULL, &soft);
	CHECK(r5 == ENG_OK && soft.simulation.regime == ENG_WHIRL_BACKWARD &&
		  fabs(soft.simulation.whirl_speed) < 0.5 * fabs(W),
	      "k_e 1e6 N/m: backward whirl slower than with 5e7 N/m (%.3f vs %.3f Hz)",
	      soft.simulation.whirl_speed / (2 * M_PI), W / (2 * M_PI));
	eng_whirl_fem_result_free(&soft);
	p.wall_stiffness = ke;

	/* the step plan, before a run: the largest step and the fewest steps */
	double hmax, nsteps;
	int rs = eng_whirl_fem_min_steps(&p, &hmax, &nsteps);
	CHECK(rs == ENG_OK &&
		  fabs(hmax - 1.0 / (ENG_WHIRL_FEM_STEPS_PER_PERIOD * bw.bending_hz_contact)) < 1e-12 * hmax &&
		  fabs(nsteps - p.duration / hmax) < 1e-9 * nsteps,
	      "step plan: largest step 1/%d of the first in-contact period (%.3g s), %.0f steps at least",
	      ENG_WHIRL_FEM_STEPS_PER_PERIOD, hmax, nsteps);
	/* a run that would need more steps than ENG_WHIRL_FEM_MAX_STEPS is refused at once */
	eng_whirl_fem_params big = p;
	big.duration = 1.01 * ENG_WHIRL_FEM_MAX_STEPS * hmax;
	eng_whirl_fem_result x;
	double t0 = eng_now();
	CHECK(eng_whirl_fem_run(&big, NULL, &x) == ENG_ERANGE && eng_now() - t0 < 1.0,
	      "%.0f s of simulation (over %ld steps): ENG_ERANGE before running", big.duration,
	      (long)ENG_WHIRL_FEM_MAX_STEPS);

	/* cancel and deadline */
	volatile int cancel = 1;
	eng_control cc = {&cancel, 0, NULL, NULL};
	CHECK(eng_whirl_fem_run(&p, &cc, &x) == ENG_ECANCEL && x.simulation.time == NULL,
	      "cancel flag: ENG_ECANCEL and an empty result");
	eng_control dl = {NULL, eng_now() - 1.0, NULL, NULL};
	CHECK(eng_whirl_fem_run(&p, &dl, &x) == ENG_ETIME, "past deadline: ENG_ETIME");
	p.friction = -0.1;
	CHECK(eng_whirl_fem_run(&p, NULL, &x) == ENG_EINVAL, "negative friction: ENG_EINVAL");
	p.friction = 0.6;
	p.clearance = 0;
	CHECK(eng_whirl_fem_run(&p, NULL, &x) == ENG_EINVAL, "zero clearance: ENG_EINVAL");
	p.clearance = dR;
	p.contact_at = 9.5;
	CHECK(eng_whirl_fem_run(&p, NULL, &x) == ENG_EINVAL, "contact below the bit: ENG_EINVAL");
	eng_whirl_fem_result_free(&fw);
	eng_whirl_fem_result_free(&bw);
}

int main(void)
{
	/* ---- slender cantilever: Euler-Bernoulli closed form -------------------------------- */
	{
		/* L/r_g ~ 1000: rotary inertia shifts mode 3 by (beta r_g)^2 / 2 ~ 3e-5; the
		 * cubic elements converge as h^4: 40 elements leave < 1e-6. Tolerance 1e-4. */
		eng_section s;
		double L = 30, od = 0.1, id = 0.05;
		/* shear made negligible (G = 1e4 E): only rotary inertia remains */
		eng_model m = one_section(&s, L, od, id, 2.1e15, ENG_LAT_CLAMPED, ENG_LAT_FREE);
		eng_fem3d_opts o = {L / 40, 0, NULL, 0, 0, 0};
		eng_fem3d *f = NULL;
		CHECK(eng_fem3d_alloc(&m, &o, &f) == ENG_OK && f, "cantilever model builds");
		CHECK(eng_fem3d_nnodes(f) == 41 && eng_fem3d_ndof(f) == 246,
		      "41 nodes, 246 dofs (6 per node)");
		double A = M_PI / 4 * (od * od - id * id), Ib = M_PI / 64 * (pow(od, 4) - pow(id, 4));
		double c = sqrt(210e9 * Ib / (7800 * A)) / (2 * M_PI * L * L);
		double bl[3] = {1.875104068711961, 4.694091132974175, 7.854757438237613};
		double hz[3];
		int nf;
		CHECK(eng_fem3d_bending_frequencies(f, -1, 0, 3, hz, &nf) == ENG_OK && nf == 3,
		      "banded bending eigen-solve");
		for (int k = 0; k < 3; k++) {
			char name[96];
			snprintf(name, sizeof(name),
				 "slender cantilever mode %d vs Euler-Bernoulli (beta L)^2", k + 1);
			CHECK_REL(hz[k], bl[k] * bl[k] * c, 1e-4, name);
		}
		eng_fem3d_free(f);
	}

	/* ---- the full 6-dof model, dense: bending pairs, axial and torsion ----------------- */
	{
		eng_section s;
		double L = 20, od = 0.1, id = 0.05;
		eng_model m = one_section(&s, L, od, id, 81e9, ENG_LAT_CLAMPED, ENG_LAT_FREE);
		eng_fem3d_opts o = {L / 40, 0, NULL, 0, 0, 0};
		eng_fem3d *f = NULL;
		eng_fem3d_alloc(&m, &o, &f);
		double hz[3];
		int nf;
		eng_fem3d_bending_frequencies(f, -1, 0, 3, hz, &nf);
		/* the full 6-dof model, dense: bending in x and y (pairs), axial and torsion */
		double *all = malloc(sizeof(double) * 246);
		int nfree;
		CHECK(dense_freqs(f, all, &nfree) == 0 && nfree == 240,
		      "dense generalized eigen-solve of the 6-dof model (240 free dofs)");
		double near;
		for (int k = 0; k < 3; k++) {
			int cnt = count_near(all, nfree, hz[k], 1e-6, &near);
			CHECK(cnt == 2, "bending mode %d appears twice (x and y planes): %d", k + 1, cnt);
		}
		/* fixed-free bar: f = (2k - 1) c / (4 L); linear elements with consistent mass are
		 * stiff by (kh)^2 / 24 = 1.1e-4 (mode 1, h = L/40): tolerance 3e-4 */
		double fa = sqrt(210e9 / 7800) / (4 * L), ft = sqrt(81e9 / 7800) / (4 * L);
		count_near(all, nfree, fa, 0, &near);
		CHECK(near <= 3e-4, "axial mode 1 (fixed-free bar) within %.1e of closed form", near);
		count_near(all, nfree, 3 * fa, 0, &near);
		CHECK(near <= 3e-3, "axial mode 2 within %.1e (tol 3e-3: (kh)^2/24 = 1e-3)", near);
		count_near(all, nfree, ft, 0, &near);
		CHECK(near <= 3e-4, "torsional mode 1 (fixed-free shaft) within %.1e of closed form", near);
		free(all);
		eng_fem3d_free(f);
	}

	/* ---- stubby cantilever: exact Timoshenko solution ---------------------------------- */
	{
		eng_section s;
		double L = 2.5, od = 0.2032, id = 0.0714, G = 81e9;
		eng_model m = one_section(&s, L, od, id, G, ENG_LAT_CLAMPED, ENG_LAT_FREE);
		double A = M_PI / 4 * (od * od - id * id), Ib = M_PI / 64 * (pow(od, 4) - pow(id, 4));
		tim_beam t = {210e9 * Ib, 0.5 * G * A, 7800 * A, 7800 * Ib, L};
		double roots[3];
		int nr = tim_roots(&t, 0.9 * sqrt(t.kGA / t.rI), 3, roots);
		CHECK(nr == 3, "exact Timoshenko cantilever: 3 roots below the cutoff");
		/* consistent-mass Timoshenko elements converge as h^2 once shear dominates the
		 * element: 100 elements leave ~3e-5 at mode 3; tolerance 1e-4, and the error of 25
		 * elements must be ~16 times larger (the h^2 rate, between 8 and 32) */
		eng_fem3d_opts o = {L / 25, 0, NULL, 0, 0, 0};
		double coarse[3];
		{
			eng_fem3d *fc = NULL;
			int nfc;
			eng_fem3d_alloc(&m, &o, &fc);
			eng_fem3d_bending_frequencies(fc, -1, 0, 3, coarse, &nfc);
			eng_fem3d_free(fc);
			o.max_element_length = L / 100;
		}
		eng_fem3d *f = NULL;
		CHECK(eng_fem3d_alloc(&m, &o, &f) == ENG_OK, "stubby cantilever model builds");
		double hz[3];
		int nf;
		eng_fem3d_bending_frequencies(f, -1, 0, 3, hz, &nf);
		double c = sqrt(210e9 * Ib / (7800 * A)) / (2 * M_PI * L * L);
		double bl[3] = {1.875104068711961, 4.694091132974175, 7.854757438237613};
		for (int k = 0; k < 3; k++) {
			char name[96];
			snprintf(name, sizeof(name), "stubby cantilever mode %d vs exact Timoshenko", k + 1);
			CHECK_REL(hz[k], roots[k] / (2 * M_PI), 1e-4, name);
			double e1 = fabs(coarse[k] - roots[k] / (2 * M_PI)),
			       e2 = fabs(hz[k] - roots[k] / (2 * M_PI));
			printf("# mode %d: error %.3e (25 elements) %.3e (100 elements)\n", k + 1, e1, e2);
			if (k == 2)
				CHECK(e1 / e2 > 8 && e1 / e2 < 32,
				      "mode 3: convergence ratio %.1f for h/4 (h^2: 16)", e1 / e2);
			double eb = bl[k] * bl[k] * c;
			double drop[3] = {0.003, 0.02, 0.05};
			CHECK((eb - hz[k]) / eb > drop[k],
			      "mode %d: shear and rotary inertia lower it below Euler-Bernoulli (%.4g < %.4g "
			      "Hz)",
			      k + 1, hz[k], eb);
		}
		eng_fem3d_free(f);
	}

	/* ---- pinned ends, a rigid stabilizer, mesh independence ------------------------------ */
	{
		eng_section s;
		double L = 18.3, od = 0.1714, id = 0.0714;
		eng_model m = one_section(&s, L, od, id, 81e9, ENG_LAT_PINNED, ENG_LAT_PINNED);
		double A = M_PI / 4 * (od * od - id * id), Ib = M_PI / 64 * (pow(od, 4) - pow(id, 4));
		double cl = sqrt(210e9 * Ib / (7800 * A)) / (2 * M_PI);
		eng_fem3d_opts o = {0.5, 0, NULL, 0, 0, 0};
		eng_fem3d *f = NULL;
		eng_fem3d_alloc(&m, &o, &f);
		double hz[2];
		int nf;
		eng_fem3d_bending_frequencies(f, -1, 0, 2, hz, &nf);
		/* (L/r_g) ~ 330: Rayleigh/Timoshenko corrections ~ (k pi r_g / L)^2 ~ 4e-4 for mode 2 */
		CHECK_REL(hz[0], cl * pow(M_PI / L, 2), 3e-4, "pinned-pinned mode 1 vs (pi/L)^2 sqrt(EI/m)");
		CHECK_REL(hz[1], cl * pow(2 * M_PI / L, 2), 1e-3,
			  "pinned-pinned mode 2 vs (2 pi/L)^2 sqrt(EI/m)");
		eng_fem3d_free(f);
		/* a rigid stabilizer at mid-span: the first mode is that of the half span */
		eng_component stab = {0};
		stab.type = ENG_COMP_STABILIZER;
		stab.at = L / 2;
		stab.stiffness = INFINITY;
		m.ncomponents = 1;
		m.components = &stab;
		o.max_element_length = 0.7; /* does not divide the half span: the mesher must */
		eng_fem3d_alloc(&m, &o, &f);
		int ns = eng_fem3d_node_at(f, L / 2);
		CHECK(fabs(eng_fem3d_node_z(f, ns) - L / 2) < 1e-9, "the stabilizer is a node");
		CHECK(eng_fem3d_fixed(f)[6 * ns] && eng_fem3d_fixed(f)[6 * ns + 1] &&
			  !eng_fem3d_fixed(f)[6 * ns + 4],
		      "a rigid stabilizer holds ux and uy, not the rotations");
		eng_fem3d_bending_frequencies(f, -1, 0, 1, hz, &nf);
		CHECK_REL(hz[0], cl * pow(M_PI / (L / 2), 2), 1e-3,
			  "two spans on a rigid stabilizer: mode 1 of the half span");
		/* a spring stabilizer interpolates between free and rigid */
		eng_fem3d_free(f);
		stab.stiffness = 1e6;
		eng_fem3d_alloc(&m, &o, &f);
		double hs;
		eng_fem3d_bending_frequencies(f, -1, 0, 1, &hs, &nf);
		CHECK(hs > cl * pow(M_PI / L, 2) && hs < hz[0], "a 1e6 N/m stabilizer lies between (%.4g Hz)",
		      hs);
		/* a wall spring at a node works the same way (the contact linearised) */
		double hw;
		eng_fem3d_free(f);
		m.ncomponents = 0;
		double mid = L / 2;
		o.nextra = 1;
		o.extra_nodes = &mid;
		eng_fem3d_alloc(&m, &o, &f);
		eng_fem3d_bending_frequencies(f, eng_fem3d_node_at(f, L / 2), 1e6, 1, &hw, &nf);
		CHECK_REL(hw, hs, 1e-9, "a spring passed to the eigen-solve equals a stabilizer spring");
		eng_fem3d_free(f);
	}

	/* ---- argument checks ---------------------------------------------------------------- */
	{
		eng_section s;
		eng_model m = one_section(&s, 10, 0.2, 0.1, 81e9, ENG_LAT_CLAMPED, ENG_LAT_FREE);
		eng_fem3d *f = NULL;
		eng_fem3d_opts o = {1e-5, 0, NULL, 0, 0, 0};
		CHECK(eng_fem3d_alloc(&m, &o, &f) == ENG_ERANGE && !f,
		      "a mesh beyond the node limit: ENG_ERANGE");
		o.max_element_length = -1;
		CHECK(eng_fem3d_alloc(&m, &o, &f) == ENG_EINVAL, "a negative element length: ENG_EINVAL");
		m.curvature.present = 1;
		m.curvature.ratio = 0.4;
		o.max_element_length = 1;
		CHECK(eng_fem3d_alloc(&m, &o, &f) == ENG_EUNSUPPORTED, "a curved string: ENG_EUNSUPPORTED");
	}
	gyroscopic_case();
	whirl_cases();
	return check_done();
}
