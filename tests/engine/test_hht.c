/* tests/engine/test_hht.c: the HHT-alpha integrator (engine/hht.c): second-order accuracy on a
 * damped SDOF and on a small FEM beam against their exact solutions, the spectral radius at
 * infinity (1 - alpha)/(1 + alpha) of the thesis' alpha (eq. 6.5, alpha in [0, 1/3]), the
 * numerical damping on an undamped oscillator (exact: none) against the roots of the method's
 * amplification matrix written here, energy conserved with alpha = 0 on an undamped beam, the
 * adaptive step control, banded cost O(nodes) per step, and the cancel flag. */
#include "check.h"
#include "contact.h"
#include "fem3d.h"
#include "hht.h"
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

/* ---- numerical damping on an undamped oscillator, against the exact solution ------------- */

/* The amplification matrix of one HHT step on x'' + w^2 x = 0, written here from eq. 6.4-6.5
 * (not from hht.c): the unknowns (q1, v1, a1) solve
 *     q1 - beta h^2 a1 = q0 + h v0 + (1/2 - beta) h^2 a0
 *     v1 - gamma h a1  = v0 + (1 - gamma) h a0
 *     a1 + (1 - alpha) w^2 q1 = -alpha w^2 q0
 * for each unit (q0, v0, a0). Returns the principal root's modulus and argument. */
static void hht_principal_root(double alpha, double wh, double *mod, double *arg)
{
	double h = 1.0, w2 = wh * wh, ga = 0.5 + alpha, be = 0.25 * (1 + alpha) * (1 + alpha);
	double A[9];
	for (int j = 0; j < 3; j++) {
		double s0[3] = {j == 0, j == 1, j == 2};
		double L[9] = {1, 0, (1 - alpha) * w2, 0, 1, 0, -be * h * h, -ga * h, 1}; /* column-major */
		double rhs[3] = {s0[0] + h * s0[1] + (0.5 - be) * h * h * s0[2], s0[1] + (1 - ga) * h * s0[2],
				 -alpha * w2 * s0[0]};
		lapack_int ip[3];
		LAPACKE_dgesv(LAPACK_COL_MAJOR, 3, 1, L, 3, ip, rhs, 3);
		for (int i = 0; i < 3; i++)
			A[i + 3 * j] = rhs[i];
	}
	double wr[3], wi[3];
	LAPACKE_dgeev(LAPACK_COL_MAJOR, 'N', 'N', 3, A, 3, wr, wi, NULL, 1, NULL, 1);
	*mod = NAN;
	*arg = NAN;
	for (int i = 0; i < 3; i++)
		if (wi[i] > 0) {
			*mod = hypot(wr[i], wi[i]);
			*arg = atan2(wi[i], wr[i]);
		}
}

typedef struct {
	double w2;
	long n, cap;
	double *E; /* energy after each step */
} energy_log;

static int log_sdof_energy(void *ctx, const eng_hht_point *p0, const eng_hht_point *p1)
{
	energy_log *l = ctx;
	if (l->n < l->cap)
		l->E[l->n++] = 0.5 * (p1->v[0] * p1->v[0] + l->w2 * p1->q[0] * p1->q[0]);
	return ENG_OK;
}

/* Mean energy over steps [k0, k0 + len). */
static double mean_energy(const energy_log *l, long k0, long len)
{
	double s = 0;
	for (long k = k0; k < k0 + len; k++)
		s += l->E[k];
	return s / (double)len;
}

/* Fixed-step HHT on x'' + w^2 x = 0 from x = 1, v = 0 (exact: E = w^2/2 forever). Returns the
 * measured decay of the cycle-averaged energy per step, ln(E2/E1) / (2 D) (the log of the
 * amplitude ratio per step), from two windows of ~10 periods D steps apart. */
static double sdof_decay(double alpha, double wh, double *endrel)
{
	double w = 2 * M_PI * 2.37, h = wh / w;
	long per = lround(2 * M_PI / wh), len = 10 * per, k1 = 4 * per, D = 150 * per, N = k1 + D + len;
	energy_log l = {w * w, 0, N, malloc(sizeof(double) * (size_t)N)};
	sdof s = {w * w, 0};
	eng_band M;
	eng_band_alloc(&M, 1, 0, 0);
	eng_band_add(&M, 0, 0, 1.0);
	eng_hht_work *wk = eng_hht_work_alloc(1, 0, 0);
	eng_hht_opts o = eng_hht_opts_default();
	o.alpha = alpha;
	o.h0 = h;
	o.adaptive = 0;
	/* Newton: |dq| <= 1e-6 atol = 1e-14 (x ~ 1): met at the second iteration of this linear
	 * problem, so every step is taken at h (checked below) */
	o.atol = 1e-8;
	o.rtol = 0;
	o.newton_tol = 1e-6;
	double q = 1, v = 0;
	eng_hht_stats st;
	int r = eng_hht_run(sdof_f, &s, &M, NULL, 0, N * h, &q, &v, NULL, &o, wk, log_sdof_energy, &l, NULL,
			    &st);
	double d = NAN;
	if (r == ENG_OK && l.n >= N && st.nreject == 0 && st.nfail == 0 && labs(st.naccept - N) <= 1) {
		d = log(mean_energy(&l, k1 + D, len) / mean_energy(&l, k1, len)) / (2.0 * D);
		*endrel = l.E[N - 1] / (0.5 * w * w) - 1;
	}
	free(l.E);
	eng_hht_work_free(wk);
	eng_band_free(&M);
	return d;
}

static void numerical_damping(void)
{
	for (int a = 0; a < 3; a++) {
		double alpha = a == 0 ? 0.0 : a == 1 ? 0.1 : 1.0 / 3.0;
		double dec[2], pred[2];
		for (int k = 0; k < 2; k++) {
			double wh = k == 0 ? 0.4 : 0.2, mod, arg, endrel = NAN;
			hht_principal_root(alpha, wh, &mod, &arg);
			dec[k] = sdof_decay(alpha, wh, &endrel);
			pred[k] = log(mod);
			if (a == 0) {
				/* alpha = 0 is the trapezoidal rule: |lambda| = 1 and the energy of the
				 * exact solution is kept to round-off over the 160 periods (1e-10) */
				CHECK(fabs(pred[k]) < 1e-14 && fabs(dec[k]) < 1e-12 && fabs(endrel) < 1e-10,
				      "alpha 0, omega h %.1f: no numerical damping (|lambda| - 1 = %.1e, measured "
				      "decay %.1e per step, energy after 160 periods %+.1e of the exact)",
				      wh, mod - 1, dec[k], endrel);
			} else {
				/* the windows average the energy over 10 periods, which leaves ~1e-4 of
				 * its in-cycle ripple against a decay of 2 D |ln lambda| >= 0.05: 1% */
				char name[120];
				snprintf(name, sizeof name,
					 "alpha %.3f, omega h %.1f: energy decay per step = ln|lambda| of eq. 6.4-6.5 "
					 "(xi %.2e)",
					 alpha, wh, -pred[k] / arg);
				CHECK_REL(dec[k], pred[k], 0.01, name);
			}
		}
		if (a > 0)
			/* the damping of the low modes vanishes fast with the step: ln|lambda| per step
			 * is O((omega h)^4) (a damping ratio O((omega h)^3)), so halving omega h divides
			 * it by about 16 (15.0 from the roots above at these omega h); the method stays
			 * second order because this is below its O(h^3) local error */
			CHECK(dec[0] / dec[1] > 13 && dec[0] / dec[1] < 17 &&
				  fabs(dec[0] / dec[1] - pred[0] / pred[1]) < 0.01 * pred[0] / pred[1],
			      "alpha %.3f: numerical damping per step falls %.2f times for omega h / 2 (roots: "
			      "%.2f; fourth order in omega h: 16)",
			      alpha, dec[0] / dec[1], pred[0] / pred[1]);
	}
}

/* ---- energy of an undamped FEM beam in free vibration -------------------------------------- */
typedef struct {
	const eng_fem3d *f;
	double *tmp;
	double E0, worst, last;
} beam_energy;

static double energy_of(const eng_fem3d *f, const double *q, const double *v, double *tmp)
{
	int n = eng_fem3d_ndof(f);
	double e = 0;
	eng_band_mv(eng_fem3d_mass(f), v, tmp);
	for (int i = 0; i < n; i++)
		e += 0.5 * v[i] * tmp[i];
	eng_band_mv(eng_fem3d_stiffness(f), q, tmp);
	for (int i = 0; i < n; i++)
		e += 0.5 * q[i] * tmp[i];
	return e;
}

static int log_beam_energy(void *ctx, const eng_hht_point *p0, const eng_hht_point *p1)
{
	beam_energy *b = ctx;
	b->last = energy_of(b->f, p1->q, p1->v, b->tmp);
	b->worst = fmax(b->worst, fabs(b->last / b->E0 - 1));
	return ENG_OK;
}

static int beam_free_f(void *ctx, double t, const double *q, const double *v, double *f, double ck, double cc,
		       eng_band *S)
{
	const eng_fem3d *fe = ctx;
	eng_band_mv(eng_fem3d_stiffness(fe), q, f);
	if (S)
		eng_band_axpy(S, ck, eng_fem3d_stiffness(fe));
	return ENG_OK;
}

static void beam_energy_case(void)
{
	eng_section s;
	eng_model m;
	beam_model(&s, &m, 9.3);
	eng_fem3d_opts fo = {9.3 / 8, 0, NULL, 0, 0, 0};
	eng_fem3d *f = NULL;
	eng_fem3d_alloc(&m, &fo, &f);
	int n = eng_fem3d_ndof(f), nf = 0, tip = 6 * (eng_fem3d_nnodes(f) - 1);
	double cmax = 0;
	for (int i = 0; i < n; i++)
		for (int j = 0; j < n; j++)
			cmax = fmax(cmax, fabs(eng_band_get(eng_fem3d_damping(f), i, j)));
	CHECK(cmax == 0.0, "undamped beam: no damping matrix");
	/* start from the static deflection under a tip load (dense solve on the free dofs): every
	 * bending mode carries energy, the highest ones with omega h up to ~50 */
	const unsigned char *fx = eng_fem3d_fixed(f);
	int *map = malloc(sizeof(int) * n);
	for (int i = 0; i < n; i++)
		if (!fx[i])
			map[nf++] = i;
	double *K = malloc(sizeof(double) * nf * nf), *rhs = calloc(nf, sizeof(double));
	lapack_int *ip = malloc(sizeof(lapack_int) * nf);
	for (int j = 0; j < nf; j++) {
		for (int i = 0; i < nf; i++)
			K[i + nf * j] = eng_band_get(eng_fem3d_stiffness(f), map[i], map[j]);
		if (map[j] == tip)
			rhs[j] = 1234.5;
	}
	LAPACKE_dgesv(LAPACK_COL_MAJOR, nf, 1, K, nf, ip, rhs, nf);
	double *q0 = calloc(n, sizeof(double)), *q = malloc(sizeof(double) * n), *v = malloc(sizeof(double) * n);
	for (int i = 0; i < nf; i++)
		q0[map[i]] = rhs[i];
	eng_hht_work *w = eng_hht_work_alloc(n, ENG_FEM3D_BAND, ENG_FEM3D_BAND);
	double *tmp = malloc(sizeof(double) * n);
	double lost[2] = {0, 0};
	for (int a = 0; a < 3; a++) {
		double alpha = a == 0 ? 0.0 : a == 1 ? 0.1 : 1.0 / 3.0;
		memcpy(q, q0, sizeof(double) * n);
		memset(v, 0, sizeof(double) * n);
		beam_energy be = {f, tmp, 0, 0, 0};
		be.E0 = energy_of(f, q, v, tmp);
		eng_hht_opts o = eng_hht_opts_default();
		o.alpha = alpha;
		o.h0 = 1e-3;
		o.adaptive = 0;
		/* Newton: |dq| <= 1e-6 atol = 1e-14 m against a 3e-2 m tip deflection */
		o.atol = 1e-8;
		o.rtol = 0;
		o.newton_tol = 1e-6;
		eng_hht_stats st;
		int r = eng_hht_run(beam_free_f, f, eng_fem3d_mass(f), fx, 0, 2.0, q, v, NULL, &o, w, log_beam_energy,
				    &be, NULL, &st);
		if (st.nfail || st.nreject || labs(st.naccept - 2000) > 1)
			r = ENG_EMAXITER; /* the step must stay at h */
		if (a == 0)
			/* the trapezoidal rule conserves q'Kq/2 + v'Mv/2 of a linear undamped system
			 * exactly; Newton converges in one iteration on a linear system, so what is left
			 * is round-off over 2000 steps: 1e-10 */
			CHECK(r == ENG_OK && be.worst < 1e-10,
			      "alpha 0: undamped beam energy conserved over 2000 steps (worst drift %.1e, tol "
			      "1e-10)",
			      be.worst);
		else {
			lost[a - 1] = 1 - be.last / be.E0;
			CHECK(r == ENG_OK && lost[a - 1] > 0 && be.worst < 0.1,
			      "alpha %.3f: the beam loses %.2e of its energy (the high modes are damped)", alpha,
			      lost[a - 1]);
		}
	}
	CHECK(lost[1] > lost[0], "alpha 1/3 dissipates more than alpha 0.1 (%.2e > %.2e)", lost[1], lost[0]);
	free(map);
	free(K);
	free(rhs);
	free(ip);
	free(q0);
	free(q);
	free(v);
	free(tmp);
	eng_hht_work_free(w);
	eng_fem3d_free(f);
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
	numerical_damping();
	beam_energy_case();
	nonlinear_case();
	return check_done();
}
