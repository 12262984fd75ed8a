/* tests/engine/test_hht.c: the HHT-alpha integrator (engine/hht.c): second-order accuracy on a
 * damped SDOF and on a small FEM beam against their exact solutions, the spectral radius at
 * infinity (1 - alpha)/(1 + alpha) of the thesis' alpha (eq. 6.5, alpha in [0, 1/3]), the
 * adaptive step control, banded cost O(nodes) per step, and the cancel flag. */
#include "check.h"
#include "fem3d.h"
#include "ode.h"

#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* ---- a linear SDOF m x'' + c x' + k x = 0 ------------------------------------------- */
typedef struct {
	double k, c;
} sdof;

static int sdof_f(void *ctx, double t, const double *q, const double *v, double *f, double ck, double cc,
		  eng_band *S)
{
	const sdof *s = ctx;
	f[0] = s->k * q[0] + s->c * v[0];
	if (S)
		eng_band_add(S, 0, 0, ck * s->k + cc * s->c);
	return ENG_OK;
}

/* x(t) of the free damped SDOF (m = 1) from x0 = 1, v0 = 0. */
static double sdof_exact(double k, double c, double t)
{
	double w = sqrt(k), z = c / (2 * w), wd = w * sqrt(1 - z * z);
	return exp(-z * w * t) * (cos(wd * t) + z * w / wd * sin(wd * t));
}

static double sdof_run(double alpha, double h, double T, long *steps, int adaptive, double rtol)
{
	sdof s = {2.37 * 2.37 * 4 * M_PI * M_PI, 0.31};
	eng_band M;
	eng_band_alloc(&M, 1, 0, 0);
	eng_band_add(&M, 0, 0, 1.0);
	eng_hht_work *w = eng_hht_work_alloc(1, 0, 0);
	eng_hht_opts o = eng_hht_opts_default();
	o.alpha = alpha;
	o.h0 = h;
	o.adaptive = adaptive;
	o.rtol = rtol;
	o.atol = rtol;
	o.newton_tol = 1e-6;
	double q = 1, v = 0;
	eng_hht_stats st;
	int r = eng_hht_run(sdof_f, &s, &M, NULL, 0, T, &q, &v, NULL, &o, w, NULL, NULL, NULL, &st);
	if (steps)
		*steps = st.naccept;
	eng_hht_work_free(w);
	eng_band_free(&M);
	return r == ENG_OK ? fabs(q - sdof_exact(s.k, s.c, T)) : NAN;
}

/* Spectral radius of the amplification matrix of one step at omega h = wh, xi = 0. */
static double spectral_radius(double alpha, double wh)
{
	double h = 1e-3, k = (wh / h) * (wh / h);
	sdof s = {k, 0};
	eng_band M;
	eng_band_alloc(&M, 1, 0, 0);
	eng_band_add(&M, 0, 0, 1.0);
	eng_hht_work *w = eng_hht_work_alloc(1, 0, 0);
	eng_hht_opts o = eng_hht_opts_default();
	o.alpha = alpha;
	o.h0 = h;
	o.atol = 1.0;
	o.rtol = 0;
	o.newton_tol = 1e-12;
	double A[9];
	for (int j = 0; j < 3; j++) {
		double st[3] = {j == 0, j == 1, j == 2}, fn = k * st[0], err;
		int it;
		eng_hht_step(sdof_f, &s, &M, NULL, 0, h, &st[0], &st[1], &st[2], &fn, &o, w, &it, &err);
		for (int i = 0; i < 3; i++)
			A[i + 3 * j] = st[i];
	}
	double wr[3], wi[3];
	LAPACKE_dgeev(LAPACK_COL_MAJOR, 'N', 'N', 3, A, 3, wr, wi, NULL, 1, NULL, 1);
	double rho = 0;
	for (int i = 0; i < 3; i++)
		rho = fmax(rho, hypot(wr[i], wi[i]));
	eng_hht_work_free(w);
	eng_band_free(&M);
	return rho;
}

/* ---- a linear FEM beam under a smooth tip load ------------------------------------- */
typedef struct {
	const eng_fem3d *f;
	int tip;
	double F0, Om;
	double *tmp;
} beam_ctx;

static int beam_f(void *ctx, double t, const double *q, const double *v, double *f, double ck, double cc,
		  eng_band *S)
{
	beam_ctx *b = ctx;
	int n = eng_fem3d_ndof(b->f);
	eng_band_mv(eng_fem3d_stiffness(b->f), q, f);
	eng_band_mv(eng_fem3d_damping(b->f), v, b->tmp);
	for (int i = 0; i < n; i++)
		f[i] += b->tmp[i];
	f[b->tip] -= b->F0 * (1 - cos(b->Om * t));
	if (S) {
		eng_band_axpy(S, ck, eng_fem3d_stiffness(b->f));
		eng_band_axpy(S, cc, eng_fem3d_damping(b->f));
	}
	return ENG_OK;
}

static void beam_model(eng_section *s, eng_model *m, double L)
{
	memset(s, 0, sizeof(*s));
	s->length = L;
	s->outer_diameter = 0.1714;
	s->inner_diameter = 0.0714;
	eng_material mt = {210e9, 81e9, 7800, 0.3, 0.5};
	s->material = mt;
	memset(m, 0, sizeof(*m));
	m->nsections = 1;
	m->sections = s;
	m->top.lateral.kind = ENG_LAT_CLAMPED;
	m->bit.lateral.kind = ENG_LAT_FREE;
}

/* Exact tip displacement of the undamped semi-discrete beam under F0 (1 - cos Om t) by modal
 * superposition (dense generalized eigenvectors of the free dofs). */
static double beam_exact(const eng_fem3d *f, int tip, double F0, double Om, double t)
{
	int n = eng_fem3d_ndof(f), m = 0;
	const unsigned char *fx = eng_fem3d_fixed(f);
	int *map = malloc(sizeof(int) * n), itip = -1;
	for (int i = 0; i < n; i++)
		if (!fx[i]) {
			if (i == tip)
				itip = m;
			map[m++] = i;
		}
	double *K = malloc(sizeof(double) * m * m), *M = malloc(sizeof(double) * m * m),
	       *w = malloc(sizeof(double) * m);
	for (int j = 0; j < m; j++)
		for (int i = 0; i < m; i++) {
			K[i + m * j] = eng_band_get(eng_fem3d_stiffness(f), map[i], map[j]);
			M[i + m * j] = eng_band_get(eng_fem3d_mass(f), map[i], map[j]);
		}
	LAPACKE_dsygv(LAPACK_COL_MAJOR, 1, 'V', 'U', m, K, m, M, m, w); /* K: M-orthonormal modes */
	double x = 0;
	for (int k = 0; k < m; k++) {
		double phi = K[itip + m * k], p = phi * F0, om2 = w[k], om = sqrt(om2);
		/* q'' + om^2 q = p (1 - cos Om t), q(0) = q'(0) = 0 */
		double qk = p / om2 * (1 - cos(om * t)) - p / (om2 - Om * Om) * (cos(Om * t) - cos(om * t));
		x += phi * qk;
	}
	free(map);
	free(K);
	free(M);
	free(w);
	return x;
}

static double beam_run(const eng_fem3d *f, int tip, double alpha, double h, double T, int adaptive,
		       double rtol, long *steps, double *cpu, const volatile int *cancel, int *status)
{
	int n = eng_fem3d_ndof(f);
	beam_ctx b = {f, tip, 1234.5, 2 * M_PI * 0.9, malloc(sizeof(double) * n)};
	double *q = calloc(n, sizeof(double)), *v = calloc(n, sizeof(double));
	eng_hht_work *w = eng_hht_work_alloc(n, ENG_FEM3D_BAND, ENG_FEM3D_BAND);
	eng_hht_opts o = eng_hht_opts_default();
	o.alpha = alpha;
	o.h0 = h;
	o.adaptive = adaptive;
	o.rtol = rtol;
	o.atol = 1e-9;
	o.newton_tol = 1e-6;
	eng_hht_stats st;
	eng_control ctl = {cancel, 0, NULL, NULL};
	clock_t c0 = clock();
	int r = eng_hht_run(beam_f, &b, eng_fem3d_mass(f), eng_fem3d_fixed(f), 0, T, q, v, NULL, &o, w, NULL,
			    NULL, &ctl, &st);
	if (cpu)
		*cpu = (double)(clock() - c0) / CLOCKS_PER_SEC;
	if (steps)
		*steps = st.naccept;
	if (status)
		*status = r;
	double x = q[tip];
	eng_hht_work_free(w);
	free(q);
	free(v);
	free(b.tmp);
	return x;
}

/* ---- a nonlinear case: a mass in a hole with the contact element, against RKF45 -------- */
typedef struct {
	double m, k, c, F0, wext;
	eng_contact ct;
} hole;

static void hole_force(const hole *h, double t, const double *q, const double *v, double *f,
		       eng_contact_state *cs)
{
	eng_contact_eval(&h->ct, q, v, cs);
	for (int i = 0; i < 3; i++)
		f[i] = h->k * q[i] + h->c * v[i] + cs->g[i];
	f[0] -= h->F0 * cos(h->wext * t);
	f[1] -= h->F0 * sin(h->wext * t);
}

static int hole_hht(void *ctx, double t, const double *q, const double *v, double *f, double ck, double cc,
		    eng_band *S)
{
	const hole *h = ctx;
	eng_contact_state cs;
	hole_force(h, t, q, v, f, &cs);
	if (S)
		for (int j = 0; j < 3; j++)
			for (int i = 0; i < 3; i++)
				eng_band_add(S, i, j,
					     ck * ((i == j) * h->k + cs.K[i + 6 * j]) +
						 cc * ((i == j) * h->c + cs.C[i + 6 * j]));
	return ENG_OK;
}

static int hole_ode(void *ctx, double t, const double *y, double *dy)
{
	const hole *h = ctx;
	double f[3];
	eng_contact_state cs;
	hole_force(h, t, y, y + 3, f, &cs);
	for (int i = 0; i < 3; i++) {
		dy[i] = y[3 + i];
		dy[3 + i] = -f[i] / h->m;
	}
	return ENG_OK;
}

static void nonlinear_case(void)
{
	/* 120 kg on 1.3e5 N/m in x, y, z, 1 mm from a 2e6 N/m wall, mu_t 0.3, mu_l 0.2, wall damping,
	 * disk 0.1 m at 1.5 Hz, pushed by 400 N turning at 1.5 Hz: in and out of contact, the
	 * friction within and beyond its regularisation (eps 0.02 m/s keeps RKF45's job modest).
	 * The reference: RKF45 at rtol 1e-10 (it agrees with rtol 1e-8 to 3e-6 of the radius). */
	hole h = {120, 1.3e5,	       150,
		  400, 2 * M_PI * 1.5, {{0, 0, 1}, 1e-3, 2e6, 1.0, 2e3, 0.3, 0.2, 0.1, 2 * M_PI * 1.5, 0.02}};
	double T = 1.3;
	double y[6] = {0, 0, 1e-4, 0, 0, 0.01};
	eng_ode_opts oo = eng_ode_opts_default();
	oo.rtol = 1e-10;
	oo.atol = 1e-13;
	eng_ode_work *ow = eng_ode_work_alloc(6);
	int so = eng_ode_rkf45(hole_ode, &h, 6, 0, T, y, &oo, ow, NULL, 0, NULL, NULL, NULL, NULL);
	eng_ode_work_free(ow);
	CHECK(so == ENG_OK, "RKF45 reference of the mass in the hole (%s)", eng_strerror(so));
	double ref = hypot(y[0], y[1]);
	double err[2];
	long nst[2];
	for (int pass = 0; pass < 2; pass++) {
		eng_band M;
		eng_band_alloc(&M, 3, 2, 2);
		for (int i = 0; i < 3; i++)
			eng_band_add(&M, i, i, h.m);
		eng_hht_work *w = eng_hht_work_alloc(3, 2, 2);
		eng_hht_opts o = eng_hht_opts_default();
		o.alpha = 0.05;
		o.h0 = 1e-5;
		o.rtol = pass ? 2.5e-10 : 1e-6;
		o.atol = 1e-12;
		o.newton_tol = 1e-4;
		o.max_newton = 20;
		double q[3] = {0, 0, 1e-4}, v[3] = {0, 0, 0.01};
		eng_hht_stats st;
		int sh = eng_hht_run(hole_hht, &h, &M, NULL, 0, T, q, v, NULL, &o, w, NULL, NULL, NULL, &st);
		err[pass] = sh == ENG_OK ? hypot(q[0] - y[0], q[1] - y[1]) : NAN;
		nst[pass] = st.naccept;
		eng_hht_work_free(w);
		eng_band_free(&M);
	}
	/* The mass strikes the wall within the first period and bounces: each contact onset is
	 * a kink of the force (its stiffness jumps from k to k + k_e), which the step control
	 * does not locate, so the error does not fall smoothly with the tolerance (it wanders
	 * between 0.5% and 4% of the radius for tolerances 1e-6 .. 2e-9, and between 1e-4 and
	 * 2e-3 around 2.5e-10). The check: 5e-3 of the radius at 2.5e-10, and ten times below the
	 * error at 1e-6. */
	CHECK(err[1] <= 5e-3 * ref,
	      "HHT with the contact element vs RKF45: |dx| %.3e m of r %.4e m (%ld steps)", err[1], ref,
	      nst[1]);
	CHECK(err[1] < 0.1 * err[0], "the tolerance governs the error (%.3e at 1e-6, %ld steps)", err[0],
	      nst[0]);
}

int main(void)
{
	/* ---- SDOF: second order for every alpha ------------------------------------------ */
	double T = 1.7;
	for (int a = 0; a < 3; a++) {
		double alpha = a == 0 ? 0.0 : a == 1 ? 0.1 : 1.0 / 3.0;
		double e1 = sdof_run(alpha, 1e-3, T, NULL, 0, 1e-8),
		       e2 = sdof_run(alpha, 0.5e-3, T, NULL, 0, 1e-8);
		/* second order: halving h divides the error by 4 (3.6 .. 4.4 for the O(h^3) terms) */
		CHECK(e2 > 0 && e1 / e2 > 3.6 && e1 / e2 < 4.4,
		      "SDOF alpha %.3f: global error %.3e -> %.3e for h/2 (ratio %.2f, second order: 4)",
		      alpha, e1, e2, e1 / e2);
		CHECK(e1 < 1e-3, "SDOF alpha %.3f: error at h = 1e-3 s below 1e-3 (%.2e)", alpha, e1);
	}

	/* ---- spectral radius (thesis alpha >= 0, Hilber's -alpha) ------------------------ */
	for (int a = 0; a < 3; a++) {
		double alpha = a == 0 ? 0.0 : a == 1 ? 0.1 : 1.0 / 3.0;
		double rinf = spectral_radius(alpha, 1e5), want = (1 - alpha) / (1 + alpha);
		/* at omega h = 1e5 the radius is within O(1/(omega h)) of its limit */
		CHECK_ABS(rinf, want, 1e-3, "spectral radius at omega h -> inf = (1 - alpha)/(1 + alpha)");
		double rlow = spectral_radius(alpha, 0.01);
		/* low modes hardly damped: 1 - rho = O(alpha (omega h)^3) */
		CHECK(rlow <= 1 + 1e-12 && rlow > 1 - 1e-5, "alpha %.3f: low modes kept (rho(0.01) = %.9f)",
		      alpha, rlow);
		double rmid = spectral_radius(alpha, 3.0);
		CHECK(rmid <= 1 + 1e-12, "alpha %.3f: unconditionally stable at omega h = 3 (rho %.4f)",
		      alpha, rmid);
	}

	/* ---- adaptive steps: the error follows the tolerance ------------------------------ */
	{
		long n1, n2;
		double e1 = sdof_run(0.1, 1e-4, T, &n1, 1, 1e-5),
		       e2 = sdof_run(0.1, 1e-4, T, &n2, 1, 1e-5 / 8);
		/* local error O(h^3): tol/8 halves the step */
		CHECK(n2 > 1.5 * n1 && n2 < 2.7 * n1, "adaptive: tol / 8 doubles the steps (%ld -> %ld)", n1,
		      n2);
		/* the global error follows the local tolerance to the power 2/3 (8^(2/3) = 4) and
		 * accumulates over ~500 steps and 4 periods: below 1e-2 at tol 1e-5 */
		CHECK(e1 / e2 > 2.5 && e1 / e2 < 6 && e1 < 1e-2,
		      "adaptive: the error falls with the tolerance (%.2e -> %.2e)", e1, e2);
	}

	/* ---- FEM beam against its exact modal solution ------------------------------------- */
	{
		eng_section s;
		eng_model m;
		beam_model(&s, &m, 9.3);
		eng_fem3d_opts fo = {9.3 / 8, 0, NULL, 0, 0, 0};
		eng_fem3d *f = NULL;
		CHECK(eng_fem3d_alloc(&m, &fo, &f) == ENG_OK, "8-element beam");
		int tip = 6 * (eng_fem3d_nnodes(f) - 1); /* ux of the tip */
		double Tb = 0.83, ex = beam_exact(f, tip, 1234.5, 2 * M_PI * 0.9, Tb);
		double x1 = beam_run(f, tip, 0.05, 2e-4, Tb, 0, 1e-8, NULL, NULL, NULL, NULL);
		double x2 = beam_run(f, tip, 0.05, 1e-4, Tb, 0, 1e-8, NULL, NULL, NULL, NULL);
		double e1 = fabs(x1 - ex), e2 = fabs(x2 - ex);
		/* the first modes (which carry the response) converge at second order; the high
		 * modes, barely excited by the smooth load, are damped by alpha: ratio 3 .. 5 */
		CHECK(e1 / e2 > 3 && e1 / e2 < 5, "beam tip: error %.3e -> %.3e for h/2 (ratio %.2f)", e1, e2,
		      e1 / e2);
		CHECK(e2 < 1e-3 * fabs(ex), "beam tip within 1e-3 of the exact %.6e m (%.6e)", ex, x2);
		eng_fem3d_free(f);
	}

	/* ---- banded cost: a mesh twice as long costs about twice per step ------------------ */
	{
		eng_section s1, s2;
		eng_model m1, m2;
		beam_model(&s1, &m1, 150);
		beam_model(&s2, &m2, 300);
		eng_fem3d_opts fo = {0.5, 0, NULL, 0, 0, 0};
		eng_fem3d *f1 = NULL, *f2 = NULL;
		eng_fem3d_alloc(&m1, &fo, &f1);
		eng_fem3d_alloc(&m2, &fo, &f2);
		double c1 = INFINITY, c2 = INFINITY;
		long n1 = 0, n2 = 0;
		for (int rep = 0; rep < 3; rep++) {
			double c;
			beam_run(f1, 6 * 300, 0.1, 1e-3, 0.1, 0, 1e-8, &n1, &c, NULL, NULL);
			c1 = fmin(c1, c);
			beam_run(f2, 6 * 600, 0.1, 1e-3, 0.1, 0, 1e-8, &n2, &c, NULL, NULL);
			c2 = fmin(c2, c);
		}
		/* a dense solver would cost 8 times; banded LU 2 times; the window allows the noise
		 * of a shared machine */
		CHECK(n1 == n2 && c2 / c1 > 1.4 && c2 / c1 < 3.2,
		      "cost per step: %d dofs %.1f us, %d dofs %.1f us (ratio %.2f, banded: 2)",
		      eng_fem3d_ndof(f1), 1e6 * c1 / n1, eng_fem3d_ndof(f2), 1e6 * c2 / n2, c2 / c1);
		/* cancel flag */
		volatile int cancel = 1;
		int st;
		beam_run(f1, 6 * 300, 0.1, 1e-3, 0.1, 0, 1e-8, NULL, NULL, &cancel, &st);
		CHECK(st == ENG_ECANCEL, "a raised cancel flag stops the run with ENG_ECANCEL");
		eng_fem3d_free(f1);
		eng_fem3d_free(f2);
	}
	nonlinear_case();
	return check_done();
}
