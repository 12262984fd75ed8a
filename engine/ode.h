/* engine/ode.h: an adaptive Runge-Kutta-Fehlberg 4(5) integrator for y' = f(t, y) with
 * embedded error control, generic over a state vector (the whirl models of sec. 5.3.3).
 *
 * The method: Fehlberg's six-stage pair (Fehlberg 1969; Hairer, Norsett & Wanner, Solving
 * ODEs I, table II.5.1). The difference of the 4th- and 5th-order solutions estimates the
 * local error of the 4th-order one; the step is accepted when, for every component i,
 *     |err_i| <= atol_i + rtol * max(|y_i(t)|, |y_i(t+h)|),
 * and the next step is h * min(5, max(0.2, 0.9 * norm^(-1/5))). The 5th-order solution is
 * the one carried on (local extrapolation, as GSL's rkf45 does), so the true local error
 * of an accepted step is smaller than the bound the controller enforced.
 *
 * Output between steps: the cubic Hermite interpolant of y and f at the two ends of the
 * step (f at the end is the next step's first stage, so the interpolant costs no extra
 * evaluation), accurate to O(h^4) locally.
 *
 * Memory: the caller allocates a workspace once (eng_ode_work_alloc); the integrator does
 * not allocate. Thread safety: distinct workspaces may be used from distinct threads. */
#ifndef ENG_ODE_H
#define ENG_ODE_H

#include "eng.h"

/* Right-hand side: writes dydt[0..n-1] = f(t, y). Returns ENG_OK, or a status that stops
 * the integration and is returned to the caller. ctx is the caller's. */
typedef int (*eng_ode_fn)(void *ctx, double t, const double *y, double *dydt);

/* Observer: called with the state at each requested output time (see eng_ode_rkf45).
 * y is borrowed for the call only. Returning anything but ENG_OK stops the integration
 * with that status. */
typedef int (*eng_ode_observer)(void *ctx, int k, double t, const double *y);

typedef struct {
	double rtol;          /* relative tolerance, >= 0 */
	double atol;          /* absolute tolerance for every component, >= 0 ... */
	const double *atol_v; /* ... or, when non-NULL, one per component (n values, >= 0) */
	double h0;            /* first trial step (s); 0: chosen from f at t0 (Hairer's rule) */
	double hmax;          /* largest step; 0: no limit other than the interval */
	long max_steps;       /* cap on attempted steps (accepted + rejected), > 0 */
} eng_ode_opts;

/* Counters of one integration. */
typedef struct {
	long naccept;     /* accepted steps */
	long nreject;     /* rejected steps */
	long nfev;        /* evaluations of f */
	double hlast;     /* last accepted step size */
	double hbig;      /* largest accepted step size */
	double max_norm;  /* largest error norm of an accepted step (<= 1 by construction) */
	double t_reached; /* time of the last accepted state */
} eng_ode_stats;

/* Sensible defaults: rtol 1e-6, atol 1e-9, automatic h0, no hmax, 10 million steps. */
eng_ode_opts eng_ode_opts_default(void);

typedef struct eng_ode_work eng_ode_work; /* opaque workspace for n components */

/* A workspace for systems of n >= 1 components; NULL on allocation failure or n < 1.
 * Caller frees with eng_ode_work_free (NULL is accepted). */
eng_ode_work *eng_ode_work_alloc(int n);
void eng_ode_work_free(eng_ode_work *w);

/* One trial step of the Fehlberg pair from (t, y) with step h, no error control:
 * y5 (5th order) and err (4th minus 5th order solution, the estimate of the 4th-order
 * local error) of n values each. f0 is f(t, y) when the caller has it, or NULL.
 * Five or six evaluations of f. Returns ENG_OK or f's status. For tests and for callers
 * that control steps themselves. */
int eng_ode_rkf45_step(eng_ode_fn f, void *ctx, eng_ode_work *w, double t, const double *y,
		       const double *f0, double h, double *y5, double *err);

/* Integrates from t0 to t1 > t0, y (n values) holding y(t0) on entry and y(t1) on return
 * (on error: the last accepted state, at stats->t_reached).
 * Output: when nout > 0, tout[0..nout-1] are increasing times in [t0, t1] and obs is
 * called once for each, in order, with the interpolated state; when tout is NULL and
 * nout >= 2, the times are the uniform grid t0 + k (t1 - t0)/(nout - 1) (the last one t1
 * exactly), which needs no array; when tout is NULL and nout == 0, obs (if any) is called
 * after every accepted step with its end state and k counting the steps from 0.
 * ctl: checked every 64 steps (ENG_ECANCEL, ENG_ETIME) and given progress (t-t0)/(t1-t0).
 * stats: may be NULL.
 * Errors: ENG_EINVAL (bad arguments, non-finite y0, tolerances all zero), ENG_EMAXITER
 * (max_steps reached, or the step fell below 1e-14 |t| ("step size underflow"), which a
 * solution that blows up or a non-finite f produces), ENG_ECANCEL, ENG_ETIME, or the
 * status of f or obs. Reentrant; w is modified. */
int eng_ode_rkf45(eng_ode_fn f, void *ctx, int n, double t0, double t1, double *y,
		  const eng_ode_opts *opts, eng_ode_work *w, const double *tout, int nout,
		  eng_ode_observer obs, void *obs_ctx, const eng_control *ctl,
		  eng_ode_stats *stats);

#endif
