/* engine/hht.h: the Hilber-Hughes-Taylor alpha integrator of thesis sec. 6.2.2 (eq. 6.4-6.6)
 * for M q'' + f(t, q, q') = 0 with a band mass matrix (hht.c). Used by the whirl simulation of
 * sec. 6.4 (whirl_fem.c) and the tests; it knows nothing of the beam model that supplies f.
 *
 * Conventions: SI units; the workspace is opaque, allocated once per run (eng_hht_work_alloc)
 * and not shared between threads; no global state. */
#ifndef ENG_HHT_H
#define ENG_HHT_H

#include "band.h"

/* The system M q'' + f(t, q, q') = 0 (eq. 6.1 with f = g_int - g_ext), M a constant band
 * matrix. The callback writes f (n values) and, when S is non-NULL, adds ck df/dq + cc df/dq'
 * into S (band kl, ku of the workspace). Returns ENG_OK or a status that stops the run. */
typedef int (*eng_hht_fn)(void *ctx, double t, const double *q, const double *v, double *f, double ck,
			  double cc, eng_band *S);

/* A state handed to the observer (borrowed for the call). */
typedef struct {
	double t;
	const double *q, *v, *a;
} eng_hht_point;

/* Called after each accepted step with its two ends; anything but ENG_OK stops the run. */
typedef int (*eng_hht_observer)(void *ctx, const eng_hht_point *p0, const eng_hht_point *p1);

typedef struct {
	double alpha;	      /* numerical damping, [0, 1/3]; gamma = 1/2 + alpha, beta = (1 + alpha)^2 / 4 */
	double h0;	      /* first (or, with adaptive == 0, every) step, s, > 0 */
	double hmin;	      /* smallest step before giving up, s, >= 0 (0: 1e-12 (t1 - t0)) */
	double hmax;	      /* largest step, s, >= 0 (0: t1 - t0) */
	int adaptive;	      /* 1: local error control; 0: fixed step h0 */
	double rtol, atol;    /* local error tolerance per dof: atol + rtol max(|q_n|, |q_n+1|) */
	const double *atol_v; /* when non-NULL, atol per dof (n values) */
	int max_newton;	      /* Newton-Raphson iterations per step, >= 1 */
	double newton_tol;    /* convergence: max |dq_i| / (atol_i + rtol |q_i|) <= newton_tol, > 0 */
	long max_steps;	      /* attempted steps, > 0 */
} eng_hht_opts;

/* alpha 0.1, rtol 1e-4, atol 1e-8, 8 Newton iterations to 1e-3, adaptive, 10 million steps;
 * h0 must still be set by the caller. */
eng_hht_opts eng_hht_opts_default(void);

typedef struct {
	long naccept, nreject; /* steps */
	long nnewton;	       /* Newton iterations (factorisations of eq. 6.6) */
	long nfail;	       /* steps rejected because Newton did not converge */
	long nfev;	       /* evaluations of f */
	double hlast, hmin_used, hmax_used;
	double t_reached; /* time of the last accepted state */
} eng_hht_stats;

typedef struct eng_hht_work eng_hht_work; /* opaque workspace */

/* A workspace for n dofs whose iteration matrix has kl sub- and ku super-diagonals (those of
 * M and of the callback's tangents). NULL on bad sizes or allocation failure. */
eng_hht_work *eng_hht_work_alloc(int n, int kl, int ku);
void eng_hht_work_free(eng_hht_work *w);

/* One HHT step of size h from (t, q, v, a) (eq. 6.4-6.6): Newton-Raphson on q_{n+1} with the
 * iteration matrix S of eq. 6.6 factored by banded LU (dgbtrf) at every iteration. On ENG_OK q,
 * v, a hold the state at t + h, *err the local error estimate (Zienkiewicz-Xie: the Newmark
 * displacement against its third-order Taylor expansion, (beta - 1/6) h^2 (a_{n+1} - a_n), in
 * the norm of the tolerances) and *iters the iterations. f_n (the force at the start, n
 * values) is passed in and replaced by f_{n+1}. Errors: ENG_EINVAL, ENG_EMAXITER (Newton did
 * not converge, produced non-finite values or met a singular iteration matrix: a smaller step
 * may cure all three; q, v, a, fn unchanged), ENG_ELAPACK, or the callback's status. held: mask of dofs held
 * at zero (may be NULL). */
int eng_hht_step(eng_hht_fn f, void *ctx, const eng_band *M, const unsigned char *held, double t, double h,
		 double *q, double *v, double *a, double *fn, const eng_hht_opts *o, eng_hht_work *w,
		 int *iters, double *err);

/* Integrates from t0 to t1 > t0 from (q, v) (n values each; a (may be NULL) receives the final
 * acceleration). The initial acceleration solves M a0 = -f(t0, q0, v0). With adaptive steps the
 * step grows or shrinks by h (0.9 / err)^(1/3) within [0.2, 2]; a step whose Newton iteration
 * fails is retried at a quarter of its size, and later steps stay below half the failed one,
 * a cap relaxed by 5% per accepted step (Newton's radius of convergence around stick-slip
 * transitions is what limits the step there, not the local error). ctl: checked every step (ENG_ECANCEL,
 * ENG_ETIME), given progress (t - t0) / (t1 - t0). stats may be NULL. Errors: ENG_EINVAL, ENG_EMAXITER
 * (max_steps, or the step fell below hmin), ENG_ECANCEL, ENG_ETIME, ENG_ESING (M singular on
 * the free dofs), ENG_ELAPACK, or the callback's or observer's status; q and v then hold the
 * last accepted state. */
int eng_hht_run(eng_hht_fn f, void *ctx, const eng_band *M, const unsigned char *held, double t0, double t1,
		double *q, double *v, double *a, const eng_hht_opts *o, eng_hht_work *w, eng_hht_observer obs,
		void *obs_ctx, const eng_control *ctl, eng_hht_stats *stats);

#endif
