/* tests/engine/test_gyro.c: gyroscopic terms of the rotating shaft (complex coordinates,
 * engine/lateral.h) and the Campbell sweeps (engine/lat_campbell.c): forward and backward
 * whirl coincide at 0 rpm; at 50-400 rpm they split as the closed form of a pinned-pinned
 * rotating Timoshenko shaft and a two-plane real FE model with a skew gyroscopic matrix say. */
#include "check.h"
#include "lateral.h"

#include <lapacke.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static eng_section sec[5];
static eng_component comp[4];

static eng_model shaft(double L, double ro, double ri, double G, eng_lateral_bc top, eng_lateral_bc bit)
{
	eng_material mat = {210e9, G, 7800, 0.3, 0.5};
	sec[0] =
	    (eng_section){.length = L, .outer_diameter = 2 * ro, .inner_diameter = 2 * ri, .material = mat};
	eng_model m = {.nsections = 1, .sections = sec};
	m.top.lateral.kind = top;
	m.bit.lateral.kind = bit;
	return m;
}

/* modal analysis: the lowest nf forward and nb backward whirl frequencies (Hz) */
static int whirls(const eng_model *m, double rpm, double wob, int both, int modes, double *fw, int nf,
		  double *bw, int nb)
{
	eng_lateral_params p = {
	    .modes = modes, .shape_points = 9, .rpm = rpm, .wob = wob, .rtol = 1e-13, .both_whirls = both};
	eng_modal_result *r = NULL;
	int *wh = NULL;
	int st = eng_modal_lateral(m, &p, NULL, &r, &wh);
	if (st)
		return st;
	int f = 0, b = 0;
	for (int k = 0; k < r->nmodes; k++) {
		if (wh[k] > 0 && f < nf)
			fw[f++] = r->modes[k].frequency_hz;
		if (wh[k] < 0 && b < nb)
			bw[b++] = r->modes[k].frequency_hz;
	}
	eng_modal_result_free(r);
	free(wh);
	return f == nf && b == nb ? 0 : -1;
}

static void test_zero_rpm(void)
{
	eng_model m = shaft(14.3, 0.1016, 0.071438, 81e9, ENG_LAT_CLAMPED, ENG_LAT_FREE);
	double fw[4], bw[4], pl[4], dummy[1];
	int st = whirls(&m, 0, 1.1e5, 1, 8, fw, 4, bw, 4);
	eng_lateral_params p = {.modes = 4, .shape_points = 9, .wob = 1.1e5, .rtol = 1e-13};
	eng_modal_result *r = NULL;
	st |= eng_modal_lateral(&m, &p, NULL, &r, NULL);
	for (int k = 0; k < 4 && !st; k++)
		pl[k] = r->modes[k].frequency_hz;
	eng_modal_result_free(r);
	(void)dummy;
	for (int k = 0; k < 4; k++) {
		/* both chains are the same real matrix at 0 rpm: equal to the root tolerance */
		CHECK_REL(st ? NAN : fw[k], bw[k], 1e-11, "0 rpm: forward = backward");
		CHECK_REL(st ? NAN : fw[k], pl[k], 1e-11, "0 rpm: forward = planar");
	}
}

/* Pinned-pinned rotating Timoshenko shaft under compression P: w = sin(kx), psi = B cos(kx),
 * k = n pi/L, is exact; the complex-coordinate equations (lateral.h) give the quartic in the
 * signed whirl frequency x = Omega (r2 = rho I (x^2 - 2 spin x), s = kGA, m = rho A):
 *   (s-P) EI k^4 - k^2 [(s-P) r2 + P s + m EI x^2] + m x^2 (r2 - s) = 0.
 * Its smallest positive root is forward mode n, its negative root nearest 0 backward mode n. */
static int pp_closed_form(double EI, double s, double m, double rI, double P, double L, int n, double spin,
			  double *fw, double *bw)
{
	double k = n * M_PI / L, k2 = k * k;
	/* coefficients of x^4 .. x^0 */
	double c4 = m * rI;
	double c3 = -2 * m * rI * spin;
	double c2 = -k2 * (s - P) * rI - k2 * m * EI - m * s;
	double c1 = 2 * k2 * (s - P) * rI * spin;
	double c0 = (s - P) * EI * k2 * k2 - k2 * P * s;
	/* companion matrix eigenvalues (LAPACK) */
	double C[16] = {0}, wr[4], wi[4];
	C[0 + 4 * 3] = -c0 / c4;
	C[1 + 4 * 3] = -c1 / c4;
	C[2 + 4 * 3] = -c2 / c4;
	C[3 + 4 * 3] = -c3 / c4;
	C[1 + 4 * 0] = C[2 + 4 * 1] = C[3 + 4 * 2] = 1;
	if (LAPACKE_dgeev(LAPACK_COL_MAJOR, 'N', 'N', 4, C, 4, wr, wi, NULL, 1, NULL, 1))
		return -1;
	double f = INFINITY, b = -INFINITY;
	for (int i = 0; i < 4; i++) {
		if (fabs(wi[i]) > 1e-6 * fabs(wr[i]))
			continue;
		if (wr[i] > 0 && wr[i] < f)
			f = wr[i];
		if (wr[i] < 0 && wr[i] > b)
			b = wr[i];
	}
	/* polish each root by Newton on the quartic (companion roots carry ~1e-12) */
	double *xs[2] = {&f, &b};
	for (int j = 0; j < 2; j++) {
		double x = *xs[j];
		for (int it = 0; it < 5; it++) {
			double pv = (((c4 * x + c3) * x + c2) * x + c1) * x + c0;
			double dp = ((4 * c4 * x + 3 * c3) * x + 2 * c2) * x + c1;
			x -= pv / dp;
		}
		*xs[j] = x;
	}
	*fw = f / (2 * M_PI);
	*bw = -b / (2 * M_PI);
	return 0;
}

static void test_closed_form(void)
{
	double L = 9.144, ro = 0.1016, ri = 0.071438, P = 2.35e5;
	eng_model m = shaft(L, ro, ri, 81e9, ENG_LAT_PINNED, ENG_LAT_PINNED);
	eng_beam_section sp;
	eng_beam_section_props(&m, &sec[0], 9.81, &sp);
	static const double rpms[3] = {50, 200, 400};
	for (int q = 0; q < 3; q++) {
		double spin = rpms[q] * 2 * M_PI / 60, fw[3], bw[3];
		int st = whirls(&m, rpms[q], P, 0, 6, fw, 3, bw, 3);
		for (int n = 1; n <= 3; n++) {
			double cf = NAN, cb = NAN;
			pp_closed_form(sp.ei, sp.ks, sp.mass, sp.rot, P, L, n, spin, &cf, &cb);
			char name[96];
			/* roots to 1e-13 both ways: 1e-9 */
			snprintf(name, sizeof name, "%g rpm pinned-pinned mode %d forward", rpms[q], n);
			CHECK_REL(st ? NAN : fw[n - 1], cf, 1e-9, name);
			snprintf(name, sizeof name, "%g rpm pinned-pinned mode %d backward", rpms[q], n);
			CHECK_REL(st ? NAN : bw[n - 1], cb, 1e-9, name);
			/* the split itself, the small difference the gyroscopic term makes */
			snprintf(name, sizeof name, "%g rpm mode %d split forward-backward", rpms[q], n);
			CHECK_REL(st ? NAN : fw[n - 1] - bw[n - 1], cf - cb, 1e-5, name);
		}
	}
}

/* Two-plane real FE of a clamped-free Rayleigh shaft (Euler-Bernoulli with rotary inertia)
 * with Hermite cubics: M q'' + spin G q' + K q = 0, q = [x-plane; y-plane] dofs (w, w').
 * The gyroscopic coupling of the rotations is skew: G = [[0, 2 Mr], [-2 Mr, 0]] (polar
 * inertia 2 rho I per length, Mr the consistent rotary matrix), forward whirl being the
 * one stiffened by spin. Solved as a state-space eigenproblem; a root i Omega (Omega > 0)
 * whose tip motion has y lagging x by 90 degrees (v_y / v_x = -i) is a forward whirl. */
/* The two-plane matrices (n = 2 nf1 dofs, nf1 = 2 ne per plane: w, w' of nodes 1..ne). */
static void fe_assemble(double L, int ne, double EI, double mA, double rI, double *K, double *M, double *G)
{
	int nf1 = 2 * ne, n = 2 * nf1;
	double h = L / ne;
	double ke[16] = {12,  6 * h,  -12, 6 * h,  6 * h, 4 * h * h, -6 * h, 2 * h * h,
			 -12, -6 * h, 12,  -6 * h, 6 * h, 2 * h * h, -6 * h, 4 * h * h};
	double me[16] = {156, 22 * h, 54,  -13 * h, 22 * h,  4 * h * h,	 13 * h,  -3 * h * h,
			 54,  13 * h, 156, -22 * h, -13 * h, -3 * h * h, -22 * h, 4 * h * h};
	double re[16] = {36,  3 * h,  -36, 3 * h,  3 * h, 4 * h * h, -3 * h, -h * h,
			 -36, -3 * h, 36,  -3 * h, 3 * h, -h * h,    -3 * h, 4 * h * h};
	for (int e = 0; e < ne; e++)
		for (int a = 0; a < 4; a++)
			for (int b = 0; b < 4; b++) {
				int ga = 2 * e + a - 2, gb = 2 * e + b - 2;
				if (ga < 0 || gb < 0)
					continue;
				double kv = EI / (h * h * h) * ke[a + 4 * b];
				double mv = mA * h / 420 * me[a + 4 * b] + rI / (30 * h) * re[a + 4 * b];
				double rv = rI / (30 * h) * re[a + 4 * b];
				for (int p = 0; p < 2; p++) {
					int o = p * nf1;
					K[(ga + o) + n * (gb + o)] += kv;
					M[(ga + o) + n * (gb + o)] += mv;
				}
				G[ga + n * (gb + nf1)] += 2 * rv;
				G[(ga + nf1) + n * gb] -= 2 * rv;
			}
}

static int fe_two_plane(double L, int ne, double EI, double mA, double rI, double spin, int nw, double *fw,
			double *bw)
{
	int nn = ne + 1, nd1 = 2 * nn, nf1 = nd1 - 2; /* clamped top removes w, w' of node 0 */
	int n = 2 * nf1, N = 2 * n, st = -1;
	double *K = calloc((size_t)n * n, sizeof(double)), *M = calloc((size_t)n * n, sizeof(double));
	double *G = calloc((size_t)n * n, sizeof(double));
	double *A = calloc((size_t)N * N, sizeof(double)), *B = calloc((size_t)N * N, sizeof(double));
	double *ar = malloc(sizeof(double) * N), *ai = malloc(sizeof(double) * N);
	double *be = malloc(sizeof(double) * N), *vr = malloc(sizeof(double) * N * N);
	if (!K || !M || !G || !A || !B || !ar || !ai || !be || !vr)
		goto out;
	fe_assemble(L, ne, EI, mA, rI, K, M, G);
	/* A = [[0, I], [-K, -spin G]], B = [[I, 0], [0, M]] */
	for (int i = 0; i < n; i++) {
		A[i + N * (n + i)] = 1;
		B[i + N * i] = 1;
		for (int j = 0; j < n; j++) {
			A[(n + i) + N * j] = -K[i + n * j];
			A[(n + i) + N * (n + j)] = -spin * G[i + n * j];
			B[(n + i) + N * (n + j)] = M[i + n * j];
		}
	}
	if (LAPACKE_dggev(LAPACK_COL_MAJOR, 'N', 'V', N, A, N, B, N, ar, ai, be, NULL, 1, vr, N))
		goto out;
	/* eigenvalue i*Omega with Omega > 0; its eigenvector is vr[:, j] + i vr[:, j+1] */
	double *f = ar + 0, *b = NULL; /* ar is not needed after ai/be: reuse as storage */
	int nfw = 0, nbw = 0;
	double *fb_store = malloc(sizeof(double) * 2 * N);
	if (!fb_store)
		goto out;
	f = fb_store;
	b = fb_store + N;
	for (int j = 0; j < N; j++) {
		if (!(be[j] > 0) || !(ai[j] > 0))
			continue;
		double om = ai[j] / be[j];
		int tipx = nf1 - 2, tipy = 2 * nf1 - 2; /* w of the last node in each plane */
		double xr = vr[tipx + N * j], xi = vr[tipx + N * (j + 1)];
		double yr = vr[tipy + N * j], yi = vr[tipy + N * (j + 1)];
		/* ratio y/x: imaginary part negative -> y lags x -> forward */
		double im = (yi * xr - yr * xi) / (xr * xr + xi * xi);
		if (im < 0)
			f[nfw++] = om;
		else if (im > 0)
			b[nbw++] = om;
	}
	for (int pass = 0; pass < 2; pass++) { /* sort ascending */
		double *v = pass ? b : f;
		int cnt = pass ? nbw : nfw;
		for (int i = 1; i < cnt; i++)
			for (int j = i; j > 0 && v[j] < v[j - 1]; j--) {
				double t = v[j];
				v[j] = v[j - 1];
				v[j - 1] = t;
			}
	}
	if (nfw >= nw && nbw >= nw) {
		for (int k = 0; k < nw; k++) {
			fw[k] = f[k] / (2 * M_PI);
			bw[k] = b[k] / (2 * M_PI);
		}
		st = 0;
	}
	free(fb_store);
out:
	free(K);
	free(M);
	free(G);
	free(A);
	free(B);
	free(ar);
	free(ai);
	free(be);
	free(vr);
	return st;
}

static void test_two_plane_fe(void)
{
	/* a short, thick clamped-free shaft spun at 400 rpm and at 3000 rpm; shear-rigid
	 * (G = 1e30 Pa) so the engine's element is the Rayleigh beam the FE discretises. */
	double L = 4.7, ro = 0.1016, ri = 0.071438;
	eng_model m = shaft(L, ro, ri, 1e30, ENG_LAT_CLAMPED, ENG_LAT_FREE);
	eng_beam_section sp;
	eng_beam_section_props(&m, &sec[0], 9.81, &sp);
	static const double rpms[2] = {400, 3000};
	for (int q = 0; q < 2; q++) {
		double spin = rpms[q] * 2 * M_PI / 60, fw[2], bw[2], ff[2], fb[2];
		int st = whirls(&m, rpms[q], 0, 0, 4, fw, 2, bw, 2);
		int fs = fe_two_plane(L, 40, sp.ei, sp.mass, sp.rot, spin, 2, ff, fb);
		for (int k = 0; k < 2; k++) {
			char name[96];
			/* 40 Hermite elements converge as h^4 from above: ~1e-8 (mode 1), ~2e-7 (mode 2) */
			snprintf(name, sizeof name, "%g rpm two-plane FE: forward mode %d", rpms[q], k + 1);
			CHECK_REL(st || fs ? NAN : fw[k], ff[k], 5e-7, name);
			snprintf(name, sizeof name, "%g rpm two-plane FE: backward mode %d", rpms[q], k + 1);
			CHECK_REL(st || fs ? NAN : bw[k], fb[k], 5e-7, name);
			/* the split relative to itself: the FE errors of the two nearly cancel (<= 1e-5) */
			snprintf(name, sizeof name, "%g rpm two-plane FE: split of mode %d", rpms[q], k + 1);
			CHECK_REL(st || fs ? NAN : fw[k] - bw[k], ff[k] - fb[k], 2e-3, name);
			CHECK(!st && fw[k] > bw[k], "%g rpm: forward whirl above backward (mode %d)", rpms[q],
			      k + 1);
		}
	}
}

/* eq. 4.17 with gyroscopics: the orbit under an imposed elliptical bit motion, from the
 * real two-plane FE (q = Re(Q e^{i Om t}), (K - Om^2 M + i Om spin G) Q = 0 with the bit's
 * x and y displacements imposed: Q_x = xc - i xs, Q_y = yc - i ys), against the engine's
 * forward + backward complex-coordinate decomposition (lateral.h). */
static void test_forced_orbit(int damped)
{
	double L = 4.7, ro = 0.1016, ri = 0.071438, rpm = 3000, fhz = 31.0;
	double xc = 1.1e-3, xs = 0.3e-3, yc = -0.2e-3, ys = 0.6e-3; /* both whirl senses */
	double ks = 2.3e6, cs = 4.1e3; /* damped: a stabilizer (eq. 4.10) at node 10 */
	eng_model m = shaft(L, ro, ri, 1e30, ENG_LAT_CLAMPED, ENG_LAT_FREE);
	if (damped) {
		comp[0] = (eng_component){
		    .type = ENG_COMP_STABILIZER, .at = L * 10 / 40, .stiffness = ks, .damping = cs};
		m.components = comp;
		m.ncomponents = 1;
	}
	eng_beam_section sp;
	eng_beam_section_props(&m, &sec[0], 9.81, &sp);
	int ne = 40, nf1 = 2 * ne, n = 2 * nf1, mid = ne / 2; /* node 20: 2.35 m */
	double *K = calloc((size_t)n * n, sizeof(double)), *M = calloc((size_t)n * n, sizeof(double));
	double *G = calloc((size_t)n * n, sizeof(double));
	lapack_complex_double *A = calloc((size_t)n * n, sizeof(lapack_complex_double));
	lapack_complex_double *Q = calloc((size_t)n, sizeof(lapack_complex_double));
	lapack_int *ip = calloc((size_t)n, sizeof(lapack_int));
	int ok = K && M && G && A && Q && ip;
	double spin = rpm * 2 * M_PI / 60, om = 2 * M_PI * fhz;
	if (ok) {
		fe_assemble(L, ne, sp.ei, sp.mass, sp.rot, K, M, G);
		int bx = nf1 - 2, by = 2 * nf1 - 2; /* the bit's w in each plane */
		eng_cplx qb[2] = {xc - I * xs, yc - I * ys};
		/* rows of the imposed dofs become identity rows with the imposed values */
		for (int j = 0; j < n; j++)
			for (int i = 0; i < n; i++)
				A[i + n * j] =
				    K[i + n * j] - om * om * M[i + n * j] + I * om * spin * G[i + n * j];
		if (damped) /* the stabilizer's spring-damper on w of node 10 in both planes */
			for (int q = 0; q < 2; q++) {
				int g = q * nf1 + 2 * 10 - 2;
				A[g + n * g] += ks + I * om * cs;
			}
		for (int q = 0; q < 2; q++) {
			int r = q ? by : bx;
			for (int j = 0; j < n; j++)
				A[r + n * j] = 0;
			A[r + n * r] = 1;
		}
		for (int i = 0; i < n; i++)
			Q[i] = 0;
		Q[bx] = qb[0];
		Q[by] = qb[1];
		ok = LAPACKE_zgesv(LAPACK_COL_MAJOR, n, 1, A, n, ip, Q, n) == 0;
	}
	double at[1] = {L * mid / ne};
	eng_orbit_params p = {.rpm = rpm,
			      .whirl_hz = fhz,
			      .xc = xc,
			      .xs = xs,
			      .yc = yc,
			      .ys = ys,
			      .duration = 0.05,
			      .nsamples = 17,
			      .flags = damped ? 0u : ENG_UNDAMPED};
	eng_orbit_result *r = NULL;
	int st = eng_whirl_orbits(&m, &p, at, 1, NULL, &r);
	double err = 0, amp = 0;
	for (int i = 0; ok && !st && i < r->nsamples; i++) {
		eng_cplx e = cexp(I * om * r->time_s[i]);
		double x = creal(Q[2 * mid - 2] * e), y = creal(Q[nf1 + 2 * mid - 2] * e);
		err = fmax(err, hypot(r->orbits[0].x_m[i] - x, r->orbits[0].y_m[i] - y));
		amp = fmax(amp, hypot(x, y));
	}
	/* 40 Hermite elements: FE error 3e-7 here (h^4); a wrong gyroscopic sign gives 3e-2 */
	int good = ok && !st && amp > 0 && err < 1e-6 * amp;
	double rel = amp > 0 ? err / amp : -1.0;
	CHECK(good, "3000 rpm elliptical bit orbit%s: mid-span orbit = two-plane gyroscopic FE (%.1e)",
	      damped ? ", damped stabilizer" : "", rel);
	eng_orbit_result_free(r);
	free(K);
	free(M);
	free(G);
	free(A);
	free(Q);
	free(ip);
}

static eng_model bha(void)
{
	eng_material mat = {210e9, 81e9, 7800, 0.3, 0.5};
	static const double len[5] = {3.81, 19.812, 10.67, 10.67, 6.238};
	static const double od[5] = {0.17145, 0.17145, 0.17145, 0.2032, 0.2032};
	static const double at[4] = {3.81, 23.622, 34.292, 44.962};
	for (int i = 0; i < 5; i++)
		sec[i] = (eng_section){
		    .length = len[i], .outer_diameter = od[i], .inner_diameter = 0.142876, .material = mat};
	for (int i = 0; i < 4; i++)
		comp[i] = (eng_component){.type = ENG_COMP_STABILIZER, .at = at[i], .stiffness = 1e6};
	eng_model m = {.nsections = 5, .sections = sec, .ncomponents = 4, .components = comp};
	m.top.lateral.kind = ENG_LAT_CLAMPED;
	m.bit.lateral.kind = ENG_LAT_FREE;
	return m;
}

static void test_campbell(void)
{
	eng_model m = bha();
	static const double rpm[6] = {0, 50, 100, 200, 300, 400};
	eng_lateral_params p = {.modes = 8, .shape_points = 41, .rtol = 1e-12};
	eng_campbell *c = NULL;
	int st = eng_campbell_lateral(&m, &p, ENG_SWEEP_RPM, rpm, 6, NULL, &c);
	int full = !st && c->ncurves == 8, mono = full, nf = 0;
	for (int k = 0; full && k < c->ncurves; k++) {
		eng_campbell_curve *cv = &c->curves[k];
		nf += cv->whirl > 0;
		for (int i = 0; i < 6; i++)
			full &= isfinite(cv->frequency_hz[i]);
		for (int i = 1; full && i < 6; i++)
			mono &= cv->whirl > 0 ? cv->frequency_hz[i] >= cv->frequency_hz[i - 1]
					      : cv->frequency_hz[i] <= cv->frequency_hz[i - 1];
	}
	CHECK(full && nf == 4, "Campbell over rpm: 8 complete curves, 4 forward (%d)", st ? -1 : c->ncurves);
	CHECK(mono, "Campbell over rpm: forward curves rise, backward curves fall with rpm");
	/* each curve's point at 400 rpm is a modal frequency of its own direction */
	double fw[4], bw[4];
	int ok = full && !whirls(&m, 400, 0, 0, 8, fw, 4, bw, 4);
	for (int k = 0; ok && k < c->ncurves; k++) {
		double v = c->curves[k].frequency_hz[5], best = INFINITY;
		for (int q = 0; q < 4; q++)
			best = fmin(best, fabs((c->curves[k].whirl > 0 ? fw[q] : bw[q]) - v));
		ok &= best < 1e-9 * v;
	}
	CHECK(ok, "Campbell over rpm: curve points are modal frequencies of their direction");
	/* pairs start together at 0 rpm (Fig. 4.9: the split is small at drilling speeds) */
	int pairs = full;
	for (int k = 0; pairs && k < c->ncurves; k++) {
		int found = 0;
		for (int q = 0; q < c->ncurves; q++)
			found |= q != k && c->curves[q].whirl == -c->curves[k].whirl &&
				 fabs(c->curves[q].frequency_hz[0] - c->curves[k].frequency_hz[0]) <
				     1e-9 * c->curves[k].frequency_hz[0];
		pairs &= found;
	}
	CHECK(pairs, "Campbell over rpm: forward/backward pairs coincide at 0 rpm");
	/* Fig. 4.9's conclusion: at drilling speeds (<= 400 rpm) the gyroscopic split of this
	 * BHA's first four modes is negligible: 0.16 % at most here, so below 0.5 % */
	double split = 0;
	for (int q = 0; ok && q < 4; q++)
		split = fmax(split, (fw[q] - bw[q]) / bw[q]);
	CHECK(ok && split > 0 && split < 5e-3, "400 rpm: forward-backward split %.3f %% (< 0.5 %%)",
	      100 * split);
	eng_campbell_free(c);

	/* over WOB (Fig. 4.10): six curves, each falling with the WOB, crossings resolved */
	static const double wob[7] = {0, 3e4, 6e4, 9e4, 1.2e5, 1.5e5, 1.8e5};
	p.modes = 6;
	st = eng_campbell_lateral(&m, &p, ENG_SWEEP_WOB, wob, 7, NULL, &c);
	full = !st && c->ncurves == 6;
	mono = full;
	for (int k = 0; full && k < c->ncurves; k++)
		for (int i = 0; i < 7; i++) {
			full &= isfinite(c->curves[k].frequency_hz[i]);
			if (i > 0)
				mono &= c->curves[k].frequency_hz[i] < c->curves[k].frequency_hz[i - 1];
		}
	CHECK(full, "Campbell over WOB: 6 complete curves (%d)", st ? -1 : c->ncurves);
	CHECK(mono, "Campbell over WOB: every curve falls with the WOB");
	eng_campbell_free(c);
}

int main(void)
{
	test_zero_rpm();
	test_closed_form();
	test_two_plane_fe();
	test_forced_orbit(0);
	test_forced_orbit(1);
	test_campbell();
	return check_done();
}
