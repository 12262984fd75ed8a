/* engine/whirl.h: bit whirl (thesis chapter 5): the kinematics of cutters on a whirling bit
 * (sec. 5.2, whirl_kin.c) and the lumped bit-holewall contact model (sec. 5.3,
 * whirl_lumped.c) with its closed-form backward whirl and its adaptive RKF45 simulation.
 *
 * Conventions: SI units; angular speeds in rad/s; the bit rotates at omega > 0, which
 * fixes the positive sense; whirl speeds are signed (negative: backward whirl). Plain
 * parameter structs in, result structs out (caller frees with the matching _free); no
 * global state, every function is reentrant. A result is only plain data, so there is no
 * opaque simulation handle: the integrator's state lives in a workspace inside one call. */
#ifndef ENG_WHIRL_H
#define ENG_WHIRL_H

#include "eng.h"
#include "limits.h"
#include "ode.h"
#include "whirl_regime.h" /* eng_whirl_regime, the steady-state window */

/* The caps of this module (ENG_WHIRL_MAX_*) are in limits.h. */
/* analysis samples per period of the fastest motion (not a limit: the sampling rule) */
#define ENG_WHIRL_SAMPLES_PER_PERIOD 32

/* ==== Kinematics (sec. 5.2) ========================================================= */

typedef struct {
	double radius; /* r_c: distance of the cutter from the bit centre, m, >= 0 */
	double phase;  /* theta_c: its angle in the bit frame at t = 0, rad */
} eng_whirl_cutter;

/* The whirl motion of a rigid bit: centre on a circle of radius whirl_radius at speed
 * whirl_speed, body rotating at rotation_speed (Fig. 5.2). */
typedef struct {
	double rotation_speed; /* omega, rad/s, > 0 */
	double whirl_speed;    /* Omega, rad/s, signed */
	double whirl_radius;   /* Delta R, m, >= 0 (R_h - R_b when the bit rolls on the wall) */
} eng_whirl_motion;

/* eq. 5.1, 5.21, 5.22: position, velocity and acceleration of the cutter (r_c, theta_c) at
 * time t in the hole frame: out = {X, Y, dX/dt, dY/dt, d2X/dt2, d2Y/dt2}. Pure. */
void eng_whirl_cutter_state(const eng_whirl_motion *m, double rc, double thc, double t,
			    double out[6]);

/* eq. 5.9: number of hole lobes N = |Omega/omega - 1| (not necessarily an integer). */
double eng_whirl_hole_lobes(double whirl_speed, double rotation_speed);

/* eq. 5.6b: the phase lag alpha = 2 pi n omega / Omega at which a cutter follows the path
 * of the cutter ahead of it after n whirl rounds (n > 0 forward, n < 0 backward; the
 * result is positive when n and Omega have the same sign). NAN when Omega == 0. */
double eng_whirl_overlap_phase(int n, double whirl_speed, double rotation_speed);

/* eq. 5.7: 1 when Omega/omega = n Z for a nonzero integer n (within rel. 1e-9), with *n
 * set (may be NULL); 0 otherwise or when blades < 1. */
int eng_whirl_overlap(double whirl_speed, double rotation_speed, int blades, int *n);

/* eq. 5.14, 5.16: rolling factor k = -(Omega/omega) Delta R / R_b (R_h - R_b replaced by
 * the whirl radius, as the text after eq. 5.12 prescribes). k = 1: pure rolling backward
 * whirl; 0 < k < 1 backward with slip; -1 <= k < 0 forward. NAN when R_b <= 0. */
double eng_whirl_rolling_factor(const eng_whirl_motion *m, double bit_radius);

/* eq. 5.15, 5.17: sliding velocity of the bit gauge on the wall, omega R_b (1 - k), m/s. */
double eng_whirl_sliding_velocity(double rotation_speed, double bit_radius, double k);

/* eq. 5.12 (5.36, 5.44 with r = Delta R): backward whirl speed without slip,
 * -R_b omega / Delta R, rad/s. NAN when whirl_radius <= 0. */
double eng_whirl_no_slip_speed(double rotation_speed, double bit_radius, double whirl_radius);

typedef struct {
	eng_whirl_motion motion;
	double bit_radius; /* R_b, m: > 0 for the rolling factor and sliding velocity; 0: none */
	int blades;        /* Z for the overlap condition eq. 5.7; 0: none */
	int ncutters;      /* 1 .. ENG_WHIRL_MAX_CUTTERS */
	const eng_whirl_cutter *cutters; /* borrowed */
	double duration;                 /* s, > 0: paths over [0, duration] */
	int npoints; /* samples per path, 2 .. ENG_WHIRL_MAX_POINTS, uniform in time */
} eng_whirl_kin_params;

typedef struct {
	double cutter_radius;          /* r_c, m */
	double phase;                  /* theta_c, rad */
	double *x, *y;                 /* eq. 5.1, m (npoints each) */
	double *vx, *vy, *speed;       /* eq. 5.21, m/s */
	double *ax, *ay, *accel;       /* eq. 5.22, m/s2 */
	double radius_min, radius_max; /* eq. 5.8: |Delta R - r_c| and Delta R + r_c, m */
	int follows; /* index of an earlier cutter on the same radius whose path this one
		        follows (eq. 5.5-5.6b with n = alpha Omega / (2 pi omega), alpha the
		        phase lag in (0, 2 pi)), or -1 */
} eng_whirl_path;

typedef struct {
	int npoints;
	double *time; /* s, npoints */
	int npaths;
	eng_whirl_path *paths;
	double speed_ratio;         /* Omega / omega */
	double hole_lobes;          /* eq. 5.9 */
	int hole_lobes_integer;     /* N is an integer: the pattern closes after one revolution */
	int overlap;                /* eq. 5.7 holds for the given blades */
	int overlap_n;              /* its n (0 when not) */
	double rolling_factor;      /* eq. 5.14/5.16, NAN without bit_radius */
	double sliding_velocity;    /* eq. 5.15/5.17, m/s, NAN without bit_radius */
	double no_slip_whirl_speed; /* eq. 5.12, rad/s, NAN without bit_radius or whirl radius */
	double bending_frequency; /* |Omega - omega|, rad/s: bending stress frequency (5.2.5) */
} eng_whirl_kin_result;

/* Cutter paths, velocities and accelerations for every cutter, and the whirl indicators.
 * On ENG_OK *out is filled (caller frees with eng_whirl_kin_result_free); on error *out
 * is empty (safe to free). Errors: ENG_EINVAL (non-finite or out-of-domain values),
 * ENG_ERANGE (too many cutters or points), ENG_ENOMEM, ENG_ECANCEL/ENG_ETIME (ctl, may
 * be NULL). */
int eng_whirl_kinematics(const eng_whirl_kin_params *p, const eng_control *ctl,
			 eng_whirl_kin_result *out);
void eng_whirl_kin_result_free(eng_whirl_kin_result *r);

/* ==== Lumped model (sec. 5.3) ======================================================= */

typedef struct {
	double mass;              /* M, kg, > 0: modal mass referred to the bit displacement */
	double stiffness;         /* K, N/m, > 0 */
	double damping_ratio;     /* zeta, >= 0: C = 2 zeta sqrt(K M) (modal damping, sec. 5.3.3) */
	double contact_stiffness; /* K_c, N/m, > 0 (eq. 5.24) */
	double clearance;         /* Delta r: the deadband of eq. 5.24, m, >= 0 */
	double bit_radius;        /* R_b, m, > 0 (eq. 5.28) */
	double friction;          /* mu_c, >= 0 (eq. 5.27) */
	double rotation_speed;    /* omega, rad/s, > 0 */
	double unbalance_force;   /* m_b e omega^2 (eq. 5.30), N, >= 0; along the bit's x axis */
	double duration;          /* s, > 0, from zero initial conditions */
	/* numerics; 0 selects the default */
	double rtol;            /* RKF45 relative tolerance, default 1e-6 */
	double slip_velocity;   /* regularisation of the sign of eq. 5.28:
				     S = tanh(v_slip / slip_velocity); default 1e-3 R_b omega */
	double settle_fraction; /* the last part of the run analysed for the steady state,
				     in (0, 1), default 0.25 */
	int output_points;      /* stored samples over [0, duration] (2 .. ENG_WHIRL_MAX_SAMPLES);
				     0: every analysis sample (32 per period of the fastest
				     motion, ENG_WHIRL_SAMPLES_PER_PERIOD), capped */
} eng_whirl_lumped_params;

/* The closed-form steady backward whirl of sec. 5.3.2. */
typedef struct {
	double whirl_speed;   /* Omega, eq. 5.38, rad/s (< 0) */
	double whirl_radius;  /* r, eq. 5.35/5.39, m */
	double omega1;        /* sqrt(K/M), rad/s */
	double omega2;        /* sqrt((K + K_c)/M): the limit |Omega| -> omega2 of eq. 5.40 */
	double contact_force; /* K_c (r - Delta r), N */
	int in_contact;       /* r > Delta r: assumption (i) of sec. 5.3.2 holds; when 0 the
			         closed form has no physical backward whirl at this speed */
} eng_whirl_closed_form;

/* Steady state of the simulation, measured over the analysis window (the last
 * settle_fraction of the run) and its two halves. */
typedef struct eng_whirl_simulation {
	eng_whirl_regime regime;
	int steady;  /* the two halves agree (see eng_whirl_window_classify, whirl_regime.h) */
	int contact; /* the bit touches the wall (r > Delta r) somewhere in the window */
	double contact_fraction; /* share of the window's samples in contact */
	double whirl_speed;      /* window mean of eq. 5.42 over the samples, rad/s */
	double whirl_radius;     /* window mean of r = sqrt(X^2 + Y^2), m */
	double radius_min, radius_max; /* over the window, m */
	double window_start;           /* s */
	int nsamples;
	double *time, *x, *y; /* stored samples, nsamples each (s, m, m) */
	eng_ode_stats ode;    /* integrator counters */
} eng_whirl_simulation;

typedef struct {
	eng_whirl_closed_form closed_form;
	eng_whirl_simulation simulation;
} eng_whirl_lumped_result;

/* ENG_OK when every parameter is finite and in its domain (see the struct), else
 * ENG_EINVAL; ENG_ERANGE when output_points exceeds ENG_WHIRL_MAX_SAMPLES or the run
 * would need more than ENG_WHIRL_MAX_STEPS steps at the stability limit. */
int eng_whirl_lumped_check(const eng_whirl_lumped_params *p);

/* eq. 5.35-5.40 from p (friction, unbalance, damping and duration are not used: the closed
 * form does not depend on them). Errors: ENG_EINVAL. */
int eng_whirl_closed_form_solve(const eng_whirl_lumped_params *p, eng_whirl_closed_form *out);

/* Integrates eq. 5.31 (contact 5.24-5.26, friction 5.27-5.29 with the sign regularised,
 * unbalance 5.30) from zero initial conditions by RKF45 (ode.h), characterises the steady
 * state and fills the closed form alongside. On ENG_OK *out is filled (caller frees with
 * eng_whirl_lumped_result_free); on error it is empty. Errors: those of
 * eng_whirl_lumped_check, ENG_ENOMEM, ENG_EMAXITER (the integrator's), ENG_ECANCEL,
 * ENG_ETIME. Progress is reported through ctl. */
int eng_whirl_lumped_run(const eng_whirl_lumped_params *p, const eng_control *ctl,
			 eng_whirl_lumped_result *out);
void eng_whirl_lumped_result_free(eng_whirl_lumped_result *r);

/* Right-hand side of eq. 5.31 for the state y = {X, Y, dX/dt, dY/dt} at time t; for
 * tests and for other integrators. */
void eng_whirl_lumped_rhs(const eng_whirl_lumped_params *p, double t, const double y[4],
			  double dydt[4]);

/* ---- Sweeps (Fig. 5.11-5.14) ------------------------------------------------------ */
typedef enum { ENG_WHIRL_SWEEP_FRICTION, ENG_WHIRL_SWEEP_ROTATION_SPEED } eng_whirl_sweep_param;

typedef struct {
	eng_whirl_sweep_param parameter;
	int n;
	double *values; /* the swept values (friction -, or rotation speed rad/s) */
	eng_whirl_regime *regime;
	int *steady, *contact;
	double *whirl_speed;        /* simulated steady whirl speed, rad/s */
	double *whirl_radius;       /* simulated steady whirl radius, m */
	double *closed_form_speed;  /* eq. 5.38 at each value, rad/s */
	double *closed_form_radius; /* eq. 5.39, m */
	/* friction sweeps: the first adjacent pair of values whose regimes change from not
	 * backward to backward brackets a critical friction coefficient (Fig. 5.11) */
	int critical_index; /* i such that values[i-1], values[i] bracket it, or -1 */
} eng_whirl_sweep_result;

/* Runs the simulation (without storing time series) for each value of the swept
 * parameter over the base parameters. values: n in 1 .. ENG_WHIRL_MAX_SWEEP, each valid
 * for the parameter (a rotation sweep with base->slip_velocity 0 regularises with the
 * default 1e-3 R_b omega of each speed). On ENG_OK *out is filled (caller frees with
 * eng_whirl_sweep_result_free); on error it is empty. Errors as eng_whirl_lumped_run. */
int eng_whirl_lumped_sweep(const eng_whirl_lumped_params *base, eng_whirl_sweep_param param,
			   const double *values, int n, const eng_control *ctl,
			   eng_whirl_sweep_result *out);
void eng_whirl_sweep_result_free(eng_whirl_sweep_result *r);

/* Bisection for the critical friction coefficient between mu_lo (whose steady regime is
 * not backward) and mu_hi (backward), to within tol (> 0): *mu_crit is the midpoint of the
 * final bracket. Each step is one simulation; the regime need not be monotone in mu, so
 * the result is a switching point inside the bracket. Errors: ENG_EINVAL (bracket does not
 * hold), those of eng_whirl_lumped_run. */
int eng_whirl_critical_friction(const eng_whirl_lumped_params *base, double mu_lo, double mu_hi,
				double tol, const eng_control *ctl, double *mu_crit);

/* Hook for a drillstring model: fills p->mass and p->stiffness from a lateral mode of the
 * string (eng_modal_result of the lateral modal analysis). The mode's modal mass and
 * stiffness belong to the shape normalised to max |value| = 1; the lumped model's
 * coordinate is the bit displacement, so both are divided by u_b^2, u_b the shape's value
 * at the bit (the point with the largest at_m). Errors: ENG_EINVAL (no shape, |u_b| below
 * 1e-6, non-positive modal values). */
int eng_whirl_lumped_from_mode(const eng_mode *mode, eng_whirl_lumped_params *p);

#endif
