/* engine/whirl_fem.h: whirl of a BHA in a hole by finite elements (thesis sec. 6.4, job kind
 * whirl.fem; whirl_fem.c): the beam model of fem3d.h with the contact element of contact.h,
 * integrated by HHT-alpha (hht.h). Used by api/kind_whirl_fem.c.
 *
 * Conventions: SI units; rotation speeds in rad/s; plain parameter struct in, result struct
 * out (caller frees with eng_whirl_fem_result_free); no global state, reentrant. */
#ifndef ENG_WHIRL_FEM_H
#define ENG_WHIRL_FEM_H

#include "eng.h"
#include "hht.h"
#include "limits.h" /* ENG_FEM3D_MAX_NODES, ENG_WHIRL_FEM_MAX_STEPS, ENG_WHIRL_MAX_SAMPLES */
#include "whirl.h"

#define ENG_WHIRL_FEM_DEFAULT_POINTS 4001 /* stored samples when the caller asks for none */
/* the largest HHT step of a whirl run is 1/20 of the shortest period of interest (rotation,
 * side force, first bending mode in contact): not a limit, the sampling rule */
#define ENG_WHIRL_FEM_STEPS_PER_PERIOD 20

typedef struct {
	const eng_model *model;	     /* borrowed; the BHA from its top (sections, stabilizers, material) */
	double max_element_length;   /* mesh density, m (0: 1 m, ENG_FEM3D_DEFAULT_ELEMENT) */
	double rotation_speed;	     /* omega, rad/s, > 0 */
	double contact_at;	     /* m from the top; NAN: the bit (the last node) */
	double clearance;	     /* Delta R, m, > 0 (the hole is larger than the disk) */
	double wall_stiffness;	     /* k_e, N/m^m, > 0 */
	double wall_damping;	     /* c, N s/m, >= 0 */
	double exponent;	     /* m; 0: 1 (linear) */
	double friction;	     /* mu_t, >= 0 */
	double axial_friction;	     /* mu_l, >= 0 */
	double disk_radius;	     /* R_d, m, > 0 */
	double side_force_amplitude; /* F_0 of eq. 6.53, N, >= 0, applied at the contact node */
	double side_force_frequency; /* omega_ext, rad/s (signed: > 0 turns with the rotation) */
	double rayleigh_mass;	     /* a, 1/s, >= 0 */
	double rayleigh_stiffness;   /* b, s, >= 0 */
	double duration;	     /* s, > 0, from zero initial conditions, no gravity */
	double hht_alpha;	     /* [0, 1/3] */
	double tolerance;	     /* relative local error per step, (0, 0.1); 0: 1e-4 */
	double settle_fraction;	     /* last part of the run analysed, (0, 1); 0: 0.25 */
	int output_points;	     /* stored samples (2 .. ENG_WHIRL_MAX_SAMPLES); 0: default */
	double slip_velocity;	     /* epsilon of eq. 6.23 and 6.29, m/s, >= 0; 0: 1e-3 (the thesis') */
} eng_whirl_fem_params;

typedef struct {
	eng_whirl_simulation simulation; /* regime, whirl speed (eq. 5.42, time mean over the
					    window), radius, contact, time series of the contact
					    point (time, x, y); .ode counts HHT steps */
	double *normal_force;		 /* nsamples: the wall's normal force, N */
	double *friction_force;		 /* nsamples: |transverse + longitudinal friction|, N */
	double *force_x, *force_y;	 /* nsamples: the contact force on the BHA in x and y, N */
	int contact_node;		 /* node of the contact element */
	double contact_z;		 /* its position, m from the top */
	int nnodes;
	double bending_hz_free;	   /* first bending frequency without the wall (Table 6.1) */
	double bending_hz_contact; /* with a wall spring k_e at the contact node */
	eng_hht_stats hht;
} eng_whirl_fem_result;

/* ENG_OK when every parameter is finite and in its domain; ENG_EINVAL otherwise; ENG_ERANGE
 * when output_points exceeds ENG_WHIRL_MAX_SAMPLES. */
int eng_whirl_fem_check(const eng_whirl_fem_params *p);

/* Builds the beam model, adds the contact element at the contact node and the rotating side
 * force F_0 (cos omega_ext t, sin omega_ext t) there, integrates from rest by HHT-alpha with
 * adaptive steps (at most 1/20 of the shortest period among rotation, side force and the first
 * bending mode in contact), and characterises the steady state of the contact point's
 * transverse motion over the last settle_fraction of the run as eng_whirl_lumped_run does
 * (halves within 1%: steady; regime from the signed whirl speed). On ENG_OK *out is filled
 * (caller frees with eng_whirl_fem_result_free); on error it is empty. Errors: those of
 * eng_whirl_fem_check and eng_fem3d_alloc, ENG_EMAXITER (more than ENG_WHIRL_FEM_MAX_STEPS
 * steps or a step collapse), ENG_ECANCEL, ENG_ETIME, ENG_ENOMEM, ENG_ELAPACK. Progress is
 * reported through ctl. */
int eng_whirl_fem_run(const eng_whirl_fem_params *p, const eng_control *ctl, eng_whirl_fem_result *out);

/* What eng_whirl_fem_run will need, before it runs: *hmax its largest step (s, the rule above,
 * with the first bending frequency of the BHA against a wall spring k_e at the contact node)
 * and *steps = duration / hmax, the fewest steps the run can take. The run refuses with
 * ENG_ERANGE when *steps exceeds ENG_WHIRL_FEM_MAX_STEPS; a caller (the api) refuses the
 * job then. Builds and frees the beam model (cost: one banded eigen-solve). Errors: those of
 * eng_whirl_fem_check, eng_fem3d_alloc and eng_fem3d_bending_frequencies; *hmax and *steps
 * are NAN on error. */
int eng_whirl_fem_min_steps(const eng_whirl_fem_params *p, double *hmax, double *steps);
void eng_whirl_fem_result_free(eng_whirl_fem_result *r);

#endif
