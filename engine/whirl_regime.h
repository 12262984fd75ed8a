/* engine/whirl_regime.h: the whirl regimes (DESIGN 5.4) and the one rule that names them from a
 * rotation speed, a whirl speed and a radius (whirl_regime.c), with the two-half analysis window
 * that measures a simulated orbit's steady state. Used by the lumped (whirl_lumped.c) and FE
 * (whirl_fem.c) simulations and meant for the identification from logs (whirlid.c).
 *
 * Conventions: angular speeds in rad/s; the bit rotates at omega > 0, which fixes the positive
 * sense; whirl speeds are signed (negative: backward). Pure functions and plain structs: no
 * allocation, reentrant. */
#ifndef ENG_WHIRL_REGIME_H
#define ENG_WHIRL_REGIME_H

#include "eng.h"

typedef enum {
	ENG_WHIRL_NONE = 0,	       /* no whirl, or no steady state reached */
	ENG_WHIRL_FORWARD_SYNCHRONOUS, /* Omega = omega */
	ENG_WHIRL_FORWARD,	       /* Omega > 0, Omega != omega */
	ENG_WHIRL_BACKWARD	       /* Omega < 0 */
} eng_whirl_regime;

/* "none", "forward_synchronous", "forward", "backward" (DESIGN 5.4); static string. */
const char *eng_whirl_regime_name(eng_whirl_regime r);

/* The simulations' tolerances (the identification from logs takes its own from its options). */
#define ENG_WHIRL_STEADY_TOL 0.01 /* the two halves of a window agree to 1% (speed and radius) */
#define ENG_WHIRL_SYNC_TOL   0.01 /* |Omega - omega| <= 1% omega: synchronous */
#define ENG_WHIRL_STILL_TOL  1e-3 /* |Omega| <= 0.1% omega: the point does not go round */

/* What separates the regimes. */
typedef struct {
	double min_radius;	/* m, >= 0: a whirl radius below it is no whirl (the point stays put) */
	double sync_tolerance;	/* |Omega - omega| <= sync_tolerance omega: forward synchronous */
	double still_tolerance; /* |Omega| <= still_tolerance omega: no whirl (an off-centre point
				   that does not go round) */
} eng_whirl_regime_rule;

/* The regime of a motion of the whirling point with rotation speed omega (> 0), whirl speed
 * Omega and whirl radius r. qualifies: the measurement stands (a simulation: its orbit is
 * steady; a log: the whirl vector turns coherently); 0 gives none. In this order: none unless
 * qualifies and r >= min_radius (NaN: none); forward synchronous when |Omega - omega| <=
 * sync_tolerance omega; none when |Omega| <= still_tolerance omega; else forward (Omega > 0) or
 * backward. With sync_tolerance + still_tolerance < 1 the order of the two middle tests does not
 * matter. Pure. */
eng_whirl_regime eng_whirl_regime_classify(const eng_whirl_regime_rule *rule, int qualifies, double omega,
					   double whirl_speed, double whirl_radius);

/* ---- Steady state of a simulated orbit ----------------------------------------------
 * A plain accumulator over the analysis window [t_start, t_end] and its two halves, fed
 * either with samples uniform in time (eng_whirl_window_add: each sample weighs one, the
 * whirl speed is eq. 5.42 at the sample) or with the steps of an integrator
 * (eng_whirl_window_add_step: each step weighs its duration, the angle it sweeps is exact),
 * one way per window. No allocation; one per simulation. */
typedef struct {
	double weight;	      /* samples, or seconds */
	double speed;	      /* sum of Omega over the samples, or the angle swept, rad */
	double radius;	      /* sum of r, or its integral over time, m (s) */
	double contact;	      /* samples, or seconds, with r above the clearance */
	double rmin, rmax;    /* m */
} eng_whirl_half;

typedef struct {
	double t_start, t_mid, clearance;
	eng_whirl_half h[2];
} eng_whirl_window;

/* The window [t_start, t_end]; clearance: r above it counts as wall contact. */
void eng_whirl_window_init(eng_whirl_window *w, double t_start, double t_end, double clearance);
/* One sample at time t (ignored before t_start): position (X, Y) and velocity (X', Y') of the
 * whirling centre. */
void eng_whirl_window_add(eng_whirl_window *w, double t, double X, double Y, double Xd, double Yd);
/* One step from (t0, X0, Y0) to (t1, X1, Y1), t1 > t0, booked in the half holding its midpoint
 * (ignored when that lies before t_start); it is in contact when r at t1 exceeds the clearance. */
void eng_whirl_window_add_step(eng_whirl_window *w, double t0, double X0, double Y0, double t1, double X1,
			       double Y1);

struct eng_whirl_simulation; /* whirl.h */
/* Fills the steady-state fields of *s (regime, steady, contact, contact_fraction, whirl_speed,
 * whirl_radius, radius_min, radius_max, window_start; the rest untouched): whirl speed and
 * radius are the window's weighted means; steady when the halves' means agree within
 * ENG_WHIRL_STEADY_TOL (speed relative to max(|Omega|, omega), radius relative to r); the
 * regime by eng_whirl_regime_classify with qualifies = steady, min_radius and the
 * ENG_WHIRL_SYNC_TOL, ENG_WHIRL_STILL_TOL tolerances. With a half empty only regime none,
 * steady 0 and window_start are set. rotation_speed: omega, rad/s. */
void eng_whirl_window_classify(const eng_whirl_window *w, double rotation_speed, double min_radius,
			       struct eng_whirl_simulation *s);

#endif
