/* engine/fem3d.h: the finite element BHA model of thesis chapter 6: 3D Timoshenko beam
 * elements with consistent mass (fem3d.c), band storage, the disk-holewall contact element of
 * sec. 6.3 (contact.c), the HHT-alpha integrator of sec. 6.2.2 (hht.c) and the whirl
 * simulation of sec. 6.4 built on them (job kind whirl.fem).
 *
 * Frame: z runs down the string axis from its top (positions as in eng_model), x and y are
 * transverse. Each node carries 6 degrees of freedom, in this order: ux uy uz rx ry rz
 * (rotations about the axes, right-handed, so that dux/dz = ry and duy/dz = -rx). Global
 * degree of freedom 6 i + k belongs to node i (top node 0), which keeps every matrix banded
 * with 11 sub- and super-diagonals whatever the mesh: a time step costs O(nodes).
 *
 * Conventions: SI units; rotation speeds in rad/s; functions that allocate end in _alloc and
 * have a _free; numerical kernels work in caller-provided workspaces and do not allocate
 * inside iterations; no global state, so distinct objects may be used from distinct threads. */
#ifndef ENG_FEM3D_H
#define ENG_FEM3D_H

#include "eng.h"
#include "whirl.h"

/* Limits of this module (each a guard on input-driven work or memory). */
#define ENG_FEM3D_DOF		     6	      /* degrees of freedom per node */
#define ENG_FEM3D_BAND		     11	      /* half bandwidth of the assembled matrices (2 nodes - 1) */
#define ENG_FEM3D_MAX_NODES	     4001     /* 24k dofs: band matrices of ~7 MB, steps of ~10 ms */
#define ENG_FEM3D_DEFAULT_ELEMENT    1.0      /* m: default largest element length */
#define ENG_WHIRL_FEM_MAX_STEPS	     4000000L /* HHT steps of one whirl run (a few minutes of CPU) */
#define ENG_WHIRL_FEM_DEFAULT_POINTS 4001     /* stored samples when the caller asks for none */
/* the largest HHT step of a whirl run is 1/20 of the shortest period of interest (rotation,
 * side force, first bending mode in contact): not a limit, the sampling rule */
#define ENG_WHIRL_FEM_STEPS_PER_PERIOD 20

/* ==== Band matrices ================================================================= */

/* An n x n matrix in LAPACK general band storage (the layout dgbtrf/dgbsv take): kl sub- and
 * ku super-diagonals, ldab = 2 kl + ku + 1 rows (the first kl rows are LU fill-in space),
 * column-major, entry (i, j) at ab[kl + ku + i - j + j ldab] for j - ku <= i <= j + kl.
 * Plain data; the owner frees ab with eng_band_free. */
typedef struct {
	int n, kl, ku, ldab;
	double *ab;
} eng_band;

/* Allocates a zero n x n band matrix (n >= 1, kl, ku >= 0). ENG_OK, ENG_EINVAL, ENG_ENOMEM;
 * on error *b is empty (safe to free). */
int eng_band_alloc(eng_band *b, int n, int kl, int ku);
void eng_band_free(eng_band *b);
void eng_band_zero(eng_band *b);
/* Entry (i, j); 0 outside the band. */
double eng_band_get(const eng_band *b, int i, int j);
/* Adds v to entry (i, j); ENG_ERANGE (nothing added) when (i, j) lies outside the band. */
int eng_band_add(eng_band *b, int i, int j, double v);
/* y = A x (n values each, y and x distinct). */
void eng_band_mv(const eng_band *a, const double *x, double *y);
/* y += s x for two band matrices of the same n; x's band must lie inside y's (ENG_EINVAL
 * otherwise). */
int eng_band_axpy(eng_band *y, double s, const eng_band *x);

/* ==== The beam model ================================================================ */

typedef struct {
	double max_element_length; /* m, > 0; 0: ENG_FEM3D_DEFAULT_ELEMENT (mesh density) */
	int nextra;		   /* positions that must be nodes (contact points), m from the top */
	const double *extra_nodes; /* borrowed, nextra values on the string */
	double rayleigh_mass;	   /* a of C = a M + b K, 1/s, >= 0 */
	double rayleigh_stiffness; /* b, s, >= 0 */
	double spin;		   /* rotation speed of the string about z, rad/s (0: none): adds
				      the gyroscopic matrix spin G to the damping matrix */
} eng_fem3d_opts;

typedef struct eng_fem3d eng_fem3d; /* opaque: mesh and assembled linear matrices */

/* Builds the model of the whole string m: nodes at every section junction, component and
 * extra position and the ends, each span divided into equal elements no longer than
 * max_element_length; 3D Timoshenko elements (axial bar, torsion, two bending planes with the
 * shear-flexible interdependent interpolation: exact static stiffness, consistent mass with
 * rotary inertia); stabilizers as lateral supports (rigid: ux = uy = 0; otherwise springs and
 * dampers in x and y), mass components and the bit mass as lumped masses (polar inertia on
 * rz), mud added mass (eq. 4.12) on the lateral translations, distributed viscous damping
 * (N s/m2) on the lateral translations plus Rayleigh damping. Boundaries: the top's lateral
 * condition from m->top.lateral, the bit's from m->bit.lateral; the top's axial and torsional
 * degrees of freedom are held (the string above carries the BHA and drives its rotation at a
 * constant speed), the bit's are free unless m->bit.axial / torsional say fixed.
 * The beam is straight and axisymmetric and is written in the inertial frame; its constant
 * spin enters through the contact element (eq. 6.20a) and, with o->spin, through the
 * gyroscopic moments of the sections (polar inertia 2 rho I per length: rho I theta_x'' +
 * 2 rho I spin theta_y' = m_x, rho I theta_y'' - 2 rho I spin theta_x' = m_y, consistent with
 * the element's rotation interpolation), a skew part of the damping matrix. Rayleigh damping
 * is built from M and K only.
 * On ENG_OK *out is a new model (caller frees with eng_fem3d_free). Errors: ENG_EINVAL (model
 * or options invalid), ENG_EUNSUPPORTED (curvature, shock subs, Squire-Whitehouse damping),
 * ENG_ERANGE (more than ENG_FEM3D_MAX_NODES nodes), ENG_ENOMEM. */
int eng_fem3d_alloc(const eng_model *m, const eng_fem3d_opts *o, eng_fem3d **out);
void eng_fem3d_free(eng_fem3d *f);

int eng_fem3d_nnodes(const eng_fem3d *f);
int eng_fem3d_ndof(const eng_fem3d *f); /* 6 nnodes */
double eng_fem3d_node_z(const eng_fem3d *f, int node);
/* The node nearest to position z (m from the top). */
int eng_fem3d_node_at(const eng_fem3d *f, double z);
/* The assembled matrices (borrowed, valid until eng_fem3d_free): mass, stiffness and
 * damping, each with kl = ku = ENG_FEM3D_BAND, and the mask of held degrees of freedom
 * (1: held at zero). Rows and columns of held dofs are assembled like the others; solvers
 * must honour the mask. */
const eng_band *eng_fem3d_mass(const eng_fem3d *f);
const eng_band *eng_fem3d_stiffness(const eng_fem3d *f);
const eng_band *eng_fem3d_damping(const eng_fem3d *f);
const unsigned char *eng_fem3d_fixed(const eng_fem3d *f);

/* The lowest nfreq (>= 1) natural frequencies (Hz, ascending) of bending in the xz plane
 * (dofs ux, ry; the yz plane is identical), undamped, with an extra lateral spring k_node
 * (N/m, >= 0; 0: none) at node spring_node (-1: none): the BHA free of the wall, or in contact
 * with a wall of linear stiffness k_node (Table 6.1). Banded generalized symmetric eigensolver
 * (LAPACK dsbgv) on the free dofs. *nfound gets how many were available (<= nfreq).
 * Errors: ENG_EINVAL, ENG_ENOMEM, ENG_ELAPACK. */
int eng_fem3d_bending_frequencies(const eng_fem3d *f, int spring_node, double k_node, int nfreq, double *hz,
				  int *nfound);

/* ==== The disk-holewall contact element (sec. 6.3) ================================== */

/* A massless rigid disk of radius R_d at a node, rotating at omega about its fixed normal n,
 * inside a circular hole of radius R_d + clearance centred on the node's reference position. */
typedef struct {
	double n[3];	       /* disk normal, unit (the string axis: 0 0 1) */
	double clearance;      /* Delta R = R_h - R_d, m, >= 0 (eq. 6.10) */
	double stiffness;      /* k_e of eq. 6.12, N/m^m, >= 0 */
	double exponent;       /* m of eq. 6.13: 1 linear, > 1 hard, < 1 soft; > 0 */
	double damping;	       /* c of eq. 6.15, N s/m, >= 0 */
	double friction;       /* mu_t, transverse, eq. 6.18, >= 0 */
	double axial_friction; /* mu_l, longitudinal, eq. 6.25, >= 0 */
	double disk_radius;    /* R_d, m, >= 0 */
	double rotation_speed; /* omega, rad/s, about n */
	double epsilon;	       /* regularisation velocity of eq. 6.23 and 6.29, m/s, > 0 (1e-3) */
} eng_contact;

/* The element's state at a displacement d (eq. 6.7: node position minus reference) and
 * velocity v of the disk centre. Forces are the element's internal force vector g (eq. 6.1:
 * the force the structure feels is -g), over the node's 6 dofs (force, moment). The tangent
 * matrices are 6 x 3 column-major, over the node's translations: K = dg/dd (eq. 6.31),
 * C = dg/dv (eq. 6.32); rotations do not enter the element (n is fixed, assumption 3). */
typedef struct {
	int in_contact;	       /* eq. 6.10 */
	double gap;	       /* |d_t| - Delta R, m */
	double u[3];	       /* contact direction, eq. 6.11 (0 when d_t = 0) */
	double normal_force;   /* f_e + f_d, clipped at 0: the wall pushes, never pulls, N */
	double elastic_force;  /* f_e, eq. 6.12, N */
	double damping_force;  /* f_d, eq. 6.15, N */
	double slip[3];	       /* v^t of eq. 6.21 (transverse contact velocity), m/s */
	double friction_force; /* |f_t + f_l|, N */
	double g[6];
	double K[18], C[18];
} eng_contact_state;

/* ENG_OK when every field is finite and in its domain (n normalised to 1 within 1e-9). */
int eng_contact_check(const eng_contact *c);

/* Forces and consistent tangents of the element (eq. 6.12-6.30 for the forces; the exact
 * derivatives of those forces for eq. 6.33-6.52, see contact.c for where they differ from the
 * printed ones). Out of contact everything is zero. Pure, reentrant. c must pass
 * eng_contact_check. */
void eng_contact_eval(const eng_contact *c, const double d[3], const double v[3], eng_contact_state *s);

/* ==== The HHT-alpha integrator (sec. 6.2.2) ========================================= */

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

/* ==== Whirl of a BHA in a hole (sec. 6.4, job kind whirl.fem) ======================= */

typedef struct {
	const eng_model *model;	     /* borrowed; the BHA from its top (sections, stabilizers, material) */
	double max_element_length;   /* mesh density, m (0: ENG_FEM3D_DEFAULT_ELEMENT) */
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
