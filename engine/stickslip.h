/* engine/stickslip.h: torsional stick-slip of a drillstring in a deviated well (issue 17):
 * the torsional wave equation per uniform section solved along its characteristics, Coulomb
 * friction along the string (soft-string normal force, survey.h), a top drive, a bit law, a
 * summary with static analytics, and the linearised stability of the rotating string.
 *
 * This header is the contract of the torsional.stick_slip kind: one params struct (SI), one
 * result struct (series + summary), alloc/free. Angular speeds are rad/s, torques N m.
 *
 * Model (per section: G, rho, J = pi (OD^4 - ID^4) / 32, c = sqrt(G / rho), Z = J sqrt(G rho),
 * the characteristic impedance), omega the spin speed, tau = GJ theta_x the torque (x down):
 *   rho J omega_t = tau_x - c_t omega + f,   tau_t = GJ omega_x,
 * c_t the distributed torsional damping: the model's damping coefficient times J/A, the same
 * decay rate c_t / (rho J) as the axial one (bar.h, eng_bar_damping; Squire-Whitehouse is
 * evaluated at the string's first torsional natural frequency), f the friction torque per
 * metre, |f| <= mu N(s) r(s), r = OD/2. The Riemann invariants
 *   alpha = tau - Z omega (travels down at c),   beta = tau + Z omega (travels up at c)
 * obey d(alpha)/dt = c (c_t omega - f) along dx/dt = +c and d(beta)/dt = -c (c_t omega - f)
 * along dx/dt = -c. */
#ifndef ENG_STICKSLIP_H
#define ENG_STICKSLIP_H

#include "eng.h"
#include "limits.h"
#include "survey.h"

/* Its caps (ENG_SS_MAX_*) are in limits.h. */

typedef enum { ENG_SS_TD_PI, ENG_SS_TD_STIFF, ENG_SS_TD_SOFT_TORQUE } eng_ss_top_drive_type;
typedef enum { ENG_SS_BIT_OFF_BOTTOM, ENG_SS_BIT_STRIBECK, ENG_SS_BIT_DETOURNAY } eng_ss_bit_law;
/* characteristics: the production scheme; upwind: Aarsnes & Shor's first-order baseline */
typedef enum { ENG_SS_CHARACTERISTICS, ENG_SS_UPWIND } eng_ss_scheme;
typedef enum { ENG_SS_SMOOTH, ENG_SS_TORSIONAL_OSCILLATION, ENG_SS_STICK_SLIP } eng_ss_regime;
typedef enum { ENG_SS_INIT_REST, ENG_SS_INIT_STEADY } eng_ss_initial;

typedef struct {
	eng_ss_top_drive_type type;
	double inertia; /* kg m2, >= 0 (PI, soft torque) */
	double speed;	/* rad/s, the setpoint, >= 0 */
	double kp;	/* N m s/rad, PI proportional gain (soft torque: computed, see below) */
	double ki;	/* N m/rad, PI integral gain (soft torque: computed) */
	double ramp;	/* s, first-order time constant of the setpoint from rest; 0: a step */
} eng_ss_top_drive;

typedef struct {
	eng_ss_bit_law law;
	double wob; /* N, >= 0 (on bottom) */
	/* stribeck: torque = wob r_bit mu(omega), mu = mu_d + (mu_s - mu_d) exp(-|omega| / v) */
	double radius;				   /* m, bit radius a (both laws) */
	double mu_static, mu_dynamic, decay_speed; /* -, -, rad/s > 0 */
	/* detournay (Richard, Germay & Detournay, J. Sound Vib. 305, 2007, eq. 1-4):
	 * cutting W_c = zeta epsilon a d, T_c = epsilon a^2 d / 2; friction W_f = sigma a l,
	 * T_f = mu gamma a W_f / 2; d = n (U(t) - U(t - t_n)), t_n the time of the last 1/n turn. */
	double epsilon;	       /* Pa, intrinsic specific energy */
	double zeta;	       /* -, ratio of the vertical to the horizontal cutting force */
	double sigma;	       /* Pa, contact stress */
	double contact_length; /* m, total wear-flat length l */
	double mu;	       /* -, wear-flat friction coefficient (0: only cutting) */
	double gamma;	       /* -, bit geometry number (> 0; 1 for a flat bit) */
	int blades;	       /* n >= 1 */
	double rop;	       /* m/s, the imposed axial speed (uncoupled; the bit does not advance */
			       /* while it does not turn: an imposed advance of a stuck bit would grow */
			       /* the depth of cut without bound; and the cut is at most what the WOB */
			       /* can press, zeta eps a d + sigma a l <= wob) / the initial speed (coupled) */
	int coupled;	       /* 1: the axial motion of the bit, M U'' = wob - W_c - W_f */
	double axial_mass;     /* kg, M of the coupled model (> 0 when coupled) */
} eng_ss_bit;

typedef struct {
	const eng_survey *survey; /* may be NULL: vertical */
	eng_normal_model normal_force;
	double mu_static, mu_dynamic; /* string-wall friction, 0 <= mu_d <= mu_s */
	/* Karnopp band (rad/s) for the study of regularisation: a node whose new speed is below it
	 * and whose torque fits within static friction sticks. 0 (the production value): the exact
	 * set-valued law, no speed threshold at all. */
	double stick_band;
	eng_ss_top_drive top_drive;
	eng_ss_bit bit;
	double duration;	/* s, > 0 */
	double output_interval; /* s, > 0 */
	/* Error control: the cell travel time dt is at most tolerance x the string's travel time
	 * (>= 1/tolerance cells), and the sum over sections of the rounding of each section's travel
	 * time to whole cells is at most tolerance x the string's travel time (the only error of the
	 * transport; sources are lumped at the nodes with O(dx^2) error). 0 < tolerance <= 0.1. */
	double tolerance;
	double settle_fraction; /* the summary uses t >= (1 - settle_fraction) duration; 0: 0.5 */
	eng_ss_scheme scheme;
	double cfl; /* upwind only: Courant number in (0, 1]; 1 is exact transport */
	/* The state at t = 0. Rest (0, the default): all at rest, the setpoint rising with the ramp.
	 * Steady: the discrete steady rotation at the setpoint Omega (the ramp unused): every cell
	 * carries the torque of sliding friction + damping + the bit's torque below it, the PI's
	 * integral holds the drive torque, the RGD bit cuts its steady depth (coupled: the depth at
	 * which the cut carries the WOB, the axial speed n d Omega / (2 pi)); then every node whose
	 * speed is not imposed turns at (1 + perturbation) Omega, a rigid-body speed perturbation.
	 * Steady needs Omega > 0 and a drive that holds the setpoint (stiff, soft torque, PI with
	 * ki > 0), and on a coupled RGD bit wob > sigma a l. */
	eng_ss_initial initial;
	double perturbation; /* steady: relative, |perturbation| <= ENG_SS_MAX_PERTURBATION */
} eng_stickslip_params;

typedef struct {
	eng_ss_regime regime;
	double severity;       /* (max - min) / (2 mean) of the bit speed, settled part */
	double period;	       /* s, mean period of the bit speed (upward mean crossings); 0: none */
	double bit_speed_max;  /* rad/s, settled part */
	double bit_speed_mean; /* rad/s, settled part */
	double surface_torque_min, surface_torque_max; /* N m, settled part */
	double stuck_fraction;			       /* fraction of the settled time the bit is at rest */
	/* static analytics (off bottom): */
	double static_friction_torque;	 /* N m: integral of mu_s N r ds */
	double twist_at_breakover;	 /* rad: integral of T_f(s) / GJ(s) ds, T_f(s) the static */
					 /* friction below s */
	double rotating_friction_torque; /* N m: integral of (mu_d N r + c_t speed) ds + the bit's */
					 /* torque at the setpoint (on bottom) */
} eng_ss_summary;

typedef struct {
	int nsamples;
	double *time, *surface_speed, *bit_speed, *surface_torque, *bit_torque;
	/* surface_torque: the torque in the string at its top (a torque sub); bit_torque: the
	 * torque the string delivers to the bit node (positive driving the bit forward) */
	eng_ss_summary summary;
	double dt;		  /* s, the time step */
	long cells;		  /* cells along the string */
	double travel_time_error; /* relative: sum |tau_i - n_i dt| / tau_total */
	double first_mode_hz;	  /* the string's first torsional frequency used by damping/soft torque */
	double soft_kp, soft_ki;  /* the tuned soft-torque gains when the top drive is soft torque */
} eng_stickslip_result;

/* Validates params against the model. ENG_OK, or ENG_EINVAL with *field (may be NULL) a
 * static name of the offending params path (e.g. "friction.dynamic", "top_drive.controller",
 * "well.survey[3].md"): survey not increasing or inclination outside [0, pi], friction
 * coefficients negative or dynamic above static, a PI controller unstable on the rigid string
 * (kp <= 0 or ki < 0 with the rigid inertia J_td + J_string + J_bit: J s^2 + kp s + ki is
 * Hurwitz iff kp > 0, ki >= 0), durations, the bit law's constants, a steady initial state
 * that does not exist ("initial", "initial_perturbation"). */
int eng_stickslip_check(const eng_model *m, const eng_stickslip_params *p, const char **field);

/* The time simulation. Cost: O(cells x steps) = O(L/(c dt) x duration/dt). ctl may be NULL
 * (cancel, deadline, progress every few thousand steps). *out: a new result, caller frees with
 * eng_stickslip_result_free. Errors: ENG_EINVAL, ENG_EUNSUPPORTED (a shock sub of finite
 * torsional stiffness, a bit with a torsional spring to ground), ENG_ERANGE (a cap), ENG_ENOMEM,
 * ENG_ECANCEL, ENG_ETIME. */
int eng_stickslip_run_alloc(const eng_model *m, const eng_stickslip_params *p, const eng_control *ctl,
			    eng_stickslip_result **out);
void eng_stickslip_result_free(eng_stickslip_result *r);

/* The static analytics of the summary without a simulation. */
int eng_stickslip_statics(const eng_model *m, const eng_stickslip_params *p, eng_ss_summary *s);

/* ---- Linearised stability ---------------------------------------------------------------
 * About steady rotation at the setpoint, the string friction (Coulomb, sliding) has zero
 * slope; the bit law's slope is a damper at the bit, c_b(s) = d(bit torque)/d(speed): for
 * Stribeck -wob a (mu_s - mu_d) exp(-omega/v) / v; for the uncoupled RGD law, whose depth of
 * cut carries the delay t0 = 2 pi / (n omega), c_b(s) = -(eps a^2 n V / (2 omega)) (1 - e^{-s t0}) / s.
 * The top drive is the impedance J_td s + kp + ki / s (stiff: a fixed end). The characteristic
 * function, exact per uniform section (transfer matrix at complex s, gamma^2 = (rho J s^2 +
 * c_t s) / GJ), F(s) = tau(L) + (J_b s^2 + c_b s) theta(L), has roots s = growth + i omega_d.
 * They are found by Newton continuation from the undamped modes (all damping scaled 0 -> 1,
 * on the real path and on complex detours either side of an end of matched impedance, where a
 * mode can pass to either neighbouring frequency: every distinct end point is kept and the
 * modes are the lowest in frequency). The linearisation point is
 * p->top_drive.speed: the bit's steady speed when the drive is stiff or has integral action
 * (ki > 0); with ki = 0 the caller passes the operating bit speed. A root the continuation
 * brings onto the real axis (|Im s| <= 1e-8 |s|: a conjugate pair that met there, e.g. the slow
 * root of the drive's integral action) is an overdamped mode: its imaginary part, numerical noise,
 * is dropped and it is listed in overdamped[], not among the modes, and the next undamped root
 * is followed instead. The critical speed: the speed below which some oscillatory mode grows
 * (a log-spaced scan down from speed_max, then bisection). */
typedef struct {
	int nmodes;
	eng_cplx *s;	       /* 1/s: growth rate (real part) + i damped angular frequency (> 0) */
	int noverdamped;       /* real roots met while tracking the modes (<= ENG_SS_MAX_OVERDAMPED) */
	double overdamped[ENG_SS_MAX_OVERDAMPED]; /* 1/s, their (real) growth rates */
	double bit_slope;      /* N m s/rad at the setpoint (Stribeck), or the s -> 0 limit (RGD) */
	double critical_speed; /* rad/s; 0: stable at every speed searched; NAN: not searched */
	int critical_mode;     /* 1-based index of the mode that crosses at critical_speed */
} eng_ss_stability;

/* nmodes (1..ENG_SS_MAX_MODES) lowest modes with omega_d > 0 at p->top_drive.speed, and the
 * critical speed searched on (0, speed_max] when speed_max > 0. Errors: ENG_EINVAL,
 * ENG_EUNSUPPORTED (the coupled RGD model), ENG_EMAXITER, ENG_ENOMEM. */
int eng_stickslip_stability_alloc(const eng_model *m, const eng_stickslip_params *p, int nmodes,
				  double speed_max, const eng_control *ctl, eng_ss_stability **out);
void eng_ss_stability_free(eng_ss_stability *s);

#endif
