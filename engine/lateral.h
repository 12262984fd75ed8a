/* engine/lateral.h: lateral vibration, Campbell diagrams and buckling of the BHA (chapter 4,
 * sec. 4.2-4.3, Appendices B, C, D): the exact beam element (rotating Timoshenko shaft under
 * axial load, its planar and curved forms, the beam-column of buckling), stabilizers, masses,
 * mud added mass, the lateral chain builder and the analyses built on the IDSM core (idsm.h).
 *
 * The beam element (beam.c).
 * One element is a uniform Timoshenko beam on [0, L] with 2 dofs per node, w (lateral
 * displacement) and psi (section rotation), and end forces S (shear, including the transverse
 * component of the axial load) and M (bending moment). Its exact dynamic stiffness comes
 * from the energy functional
 *   a(w, psi) = int EI (psi' + w/R^2)^2 + kGA (w' - psi)^2 - P (w'^2 - w^2/R^2)
 *             - Omega^2 m~ w^2 - rho I (Omega^2 - 2 spin Omega) psi^2 dx,
 * with P the axial compression (negative: tension), m~ = m - 2 rho I / R^2 (eq. 4.9; m the
 * translational mass per length with the mud added mass of eq. 4.12), R the radius of
 * curvature (eq. 4.9, App. C; R = infinity: straight) and Omega the whirl frequency.
 *
 * Rotating shaft in complex coordinates (replaces the 8x8 sine/cosine state of eq. 4.7):
 * with z = X + iY, the Timoshenko shaft of eq. 4.1 (polar inertia 2 rho I per length)
 * obeys, per length, rho A z_tt - [kGA (z' - phi)]' + P z'' = 0 and
 * rho I phi_tt - 2 i rho I spin phi_t - EI phi'' - kGA (z' - phi) = 0, where phi is the
 * complex section rotation. A whirl z = W(x) exp(i Omega t), Omega signed (Omega > 0 forward,
 * Omega < 0 backward whirl), turns the gyroscopic term into a real rotary-inertia term
 * rho I (Omega^2 - 2 spin Omega) psi: for each whirl direction the dynamic stiffness is real
 * symmetric, and the two directions are two real chains. With spin = 0 both are the planar
 * beam. The higher-order P^2 terms of Choi's consistent eq. 4.1 (relative size P/kGA, below
 * 1e-3 for drill collars) are not modelled. The stability of the WW count: for the backward
 * direction -dD/d|Omega| is positive definite; for the forward direction D/Omega has the
 * derivative -K/Omega^2 - M, negative definite whenever the static stiffness K is positive
 * definite (the string is below its buckling load), so the count of negative eigenvalues of
 * D is still the number of whirl frequencies below Omega (eng_modal_lateral checks K > 0).
 *
 * How D is computed (DESIGN 3.1): the element is split into 2^k equal pieces, each short
 * enough that (i) the Taylor series of its state transfer matrix exp(A h) (state w, psi, S,
 * M, scaled by h to be dimensionless, with scaling and squaring) stays well conditioned, and
 * (ii) its clamped-clamped operator is provably positive definite at the current parameter
 * (bound in beam.c). The piece's D follows from its own transfer matrix (eq. 2.19); the
 * element's D is then obtained by k exact doublings (condensation of the middle node of two
 * equal pieces), so nothing overflows for long elements at high frequency, and the element's
 * clamped-clamped count J0 is the Wittrick-Williams count of the doublings:
 * J0(2h) = 2 J0(h) + negative eigenvalues of the middle node's 2x2 pivot, with J0(piece) = 0.
 * dD/d(omega) is exact to rounding by the complex step (the whole computation is analytic in
 * the parameter). Short elements at low frequency are one piece: one transfer matrix. */
#ifndef ENG_LATERAL_H
#define ENG_LATERAL_H

#include "idsm.h"

/* What the chain parameter omega means for a beam element. */
typedef enum {
	ENG_BEAM_FREQUENCY = 0, /* omega is |Omega|, the whirl frequency (rad/s); P = load */
	ENG_BEAM_LOAD = 1	/* buckling: Omega = 0 and P = load + load_rate * omega (N) */
} eng_beam_param;

/* A uniform beam element: plain data, copied into the chain. */
typedef struct {
	double length;	  /* m, > 0 */
	double ei;	  /* bending stiffness E I, N m2 */
	double ks;	  /* shear stiffness kappa G A, N (INFINITY: Euler-Bernoulli) */
	double mass;	  /* translational mass per length, kg/m (steel + mud added mass) */
	double rot;	  /* rotary inertia per length rho I, kg m (0: no rotary inertia) */
	double spin;	  /* rotation speed of the string, rad/s (0: not rotating) */
	int whirl;	  /* +1 forward, -1 backward: the sign of Omega (0 taken as +1) */
	double load;	  /* axial compression P, N (negative: tension) */
	double load_rate; /* ENG_BEAM_LOAD: dP/d(omega), >= 0 (1: omega is the load in N) */
	double curvature; /* 1/R, 1/m (0: straight) */
	eng_beam_param param;
} eng_beam;

/* The element's exact dynamic stiffness (eng_element_dsm_fn; data is an eng_beam).
 * D: 4x4 column-major over [w1, psi1, w2, psi2], real symmetric (stored complex);
 * dD: dD/d(omega) or NULL; j0: the element's count of negative eigenvalues of its clamped-
 * clamped operator at omega (its clamped-clamped frequencies, or buckling loads, below omega).
 * Errors: ENG_EINVAL (non-physical data, P >= kGA), ENG_ESING (omega is numerically a pole of
 * a piece: retry at a nearby omega), ENG_ERANGE (more than 2^40 pieces needed). Thread-safe. */
int eng_beam_dsm(const void *data, double omega, unsigned flags, eng_cplx *D, eng_cplx *dD, int *j0);

/* Interior response (eng_element_shape_fn): out[0] = w(x), out[1] = psi(x) from the end
 * displacements u[4] at omega, by exact condensation of the two parts [0, x] and [x, L]. */
int eng_beam_shape(const void *data, double omega, unsigned flags, double x, const eng_cplx *u,
		   eng_cplx *out);

/* eng_element_split_fn for eng_beam data: the pieces [0, t length] and [t length, length]
 * (the load of a buckling chain's piece is the element's: P is uniform over it). */
int eng_beam_split(const void *data, double t, void *left, void *right);

/* The first-order state transfer matrix of the element (eq. 2.16, App. B/C in the state
 * [w, psi, S, M]): T (4x4 column-major) maps the state at x = 0 to the state at x = len
 * (0 < len <= length) at omega. For recovering states of short spans (whirl orbits); long
 * spans lose digits as every transfer product does. */
int eng_beam_transfer(const eng_beam *b, double omega, double len, eng_cplx *T);

/* Section data of a model section for the lateral field: EI, kGA, translational mass per
 * length with the mud added mass of eq. 4.12 (rho_eff (Ao - Ai) = rho A + rho_mud (Cm Ao + Ai);
 * the added mass moves with the section but does not rotate with it, so rot = rho I of the
 * steel alone), rho I, and the buoyed weight per length (N/m, gravity g). */
typedef struct {
	double ei, ks, mass, rot, weight;
} eng_beam_section;
void eng_beam_section_props(const eng_model *m, const eng_section *s, double g, eng_beam_section *out);

/* Nodal terms (eng_nodal_fn, 2x2 over [w, psi]); data layouts below. */
typedef struct {
	double k;	      /* lateral stiffness N/m (stabilizer eq. 4.10, end spring Fig. 4.7a/d) */
	double c;	      /* lateral viscous damping N s/m (dropped with ENG_UNDAMPED) */
	double kr;	      /* rotational stiffness N m/rad */
	double mass;	      /* lumped mass kg (bit eq. 4.11, mass components), omega = Omega */
	double jt;	      /* transverse mass moment of inertia kg m2 */
	int whirl;	      /* sign of Omega for the damping term i Omega c */
	eng_beam_param param; /* ENG_BEAM_LOAD: masses ignored (static) */
} eng_lateral_node;
int eng_lateral_node_fn(const void *data, double omega, unsigned flags, eng_cplx *K, eng_cplx *dK);

/* ---- The lateral chain of a model ------------------------------------------------------ */
typedef enum { ENG_LOAD_UNIFORM = 0, ENG_LOAD_DISTRIBUTED = 1 } eng_axial_load;

typedef struct {
	eng_beam_param param; /* frequency (modal) or load (buckling) as the chain parameter */
	double spin;	      /* rad/s */
	int whirl;	      /* +1 forward, -1 backward */
	double wob;	      /* N, compression at the bit (frequency chains) */
	eng_axial_load axial_load;
	double g;	   /* gravity, m/s2 (<= 0: ENG_STANDARD_GRAVITY, 9.80665) */
	double load_tol;   /* distributed load: the largest change of P over one sub-element
			      as a fraction of max |P| (<= 0: 0.005); P is taken at its midpoint */
	int use_curvature; /* honour model->curvature (in-plane, non-rotating) */
} eng_lateral_opts;

/* Builds the lateral chain (nd = 2: w, psi) of a model from the top (node 0) to the bit
 * (last node). Nodes at the top, section junctions, components, extra_at positions, the bit,
 * and the sub-element ends of a distributed load. Stabilizers: spring-damper (eq. 4.10) or,
 * when rigid (stiffness INFINITY), a fixed displacement; masses add mass; the bit mass (eq.
 * 4.11); top and bit ends by Fig. 4.7 (eng_end_lateral). The bit and the positions in
 * master_at are masters. Buckling chains (param = ENG_BEAM_LOAD): the parameter is the WOB,
 * P(x) = WOB - (weight of the string between x and the bit) when distributed.
 * *out: new chain, caller frees. master_node (may be NULL): node of each master_at.
 * Errors: ENG_EINVAL, ENG_ENOMEM, ENG_ERANGE (too many sub-elements). */
int eng_lateral_chain_alloc(const eng_model *m, const eng_lateral_opts *o, const double *master_at,
			    int nmasters, const double *extra_at, int nextra, eng_chain **out,
			    int *master_node);

/* Radius of curvature (m) of the model: from the radius, or from the ratio xi = h/L of eq.
 * 4.17 (Fig. 4.11: a circular arc of length L, the BHA length, whose sagitta h over its chord
 * c is xi: h/c = tan(phi/4)/2 for the arc's central angle phi, so phi = 4 atan(2 xi),
 * R = L/phi). INFINITY when no curvature. */
double eng_lateral_radius(const eng_model *m);

/* The mode of the chain built with opts at its natural frequency (or critical load) omega:
 * lateral displacement at npts equally spaced points from the top to the bit (at, value:
 * caller arrays of npts), normalised to max |value| = 1, positive at its peak; modal_mass
 * (may be NULL): eq. 2.14a for that normalisation. Splits an element sitting on its own
 * clamped-clamped frequency and retries. Errors: core errors, ENG_ESING. */
int eng_lateral_mode_shape(const eng_model *m, const eng_lateral_opts *o, double omega, int npts, double *at,
			   double *value, double *modal_mass);

/* ---- Reduction to the bit (eq. 4.14-4.15) ------------------------------------------------ */
/* The restrained dynamic stiffness at the bit of the chain built with opts (master: the bit
 * only), at whirl frequency omega (rad/s): D4 (eq. 4.14; for one whirl direction: 2x2 over
 * [w, psi] of the complex coordinate, order written to *order) and D2 (eq. 4.15: rotation
 * condensed with zero moment, 1x1: the bit force per bit displacement). Damped unless flags
 * has ENG_UNDAMPED. Errors as eng_chain_restrained; ENG_EUNSUPPORTED if the bit is fixed. */
int eng_lateral_bit_stiffness(const eng_model *m, const eng_lateral_opts *o, double omega, unsigned flags,
			      eng_cplx *D4, int *order, eng_cplx *D2);

/* ---- Modal analysis --------------------------------------------------------------------- */
typedef struct {
	int modes;	      /* how many, >= 1 */
	double max_frequency; /* Hz; <= 0: the first `modes` */
	int shape_points;     /* >= 2 */
	double rpm;	      /* rotation speed, rev/min */
	double wob;	      /* N, compression at the bit */
	eng_axial_load axial_load;
	double rtol;	   /* <= 0: 1e-10 */
	int use_curvature; /* honour model->curvature (requires rpm == 0) */
	int both_whirls;   /* forward and backward chains even at 0 rpm (Campbell over rpm) */
} eng_lateral_params;

/* Natural (whirl) frequencies and shapes of the BHA: none missed up to max_frequency (WW on
 * the forward and the backward chain when rotating; one planar chain when not). *out: new
 * result (frequencies ascending), caller frees with eng_modal_result_free. *whirl (may be
 * NULL): a new array of nmodes (caller frees with free): +1 forward, -1 backward, 0 planar.
 * count_below_max counts both directions. Errors: ENG_EINVAL, ENG_EUNSUPPORTED (buckled under
 * the WOB; curvature with rotation), core errors. */
int eng_modal_lateral(const eng_model *m, const eng_lateral_params *p, const eng_control *ctl,
		      eng_modal_result **out, int **whirl);

/* ---- Campbell diagrams ----------------------------------------------------------------- */
typedef struct {
	int mode;	      /* 1-based curve number */
	int whirl;	      /* +1, -1, 0 */
	double *frequency_hz; /* npoints values (NAN where the curve left the band) */
} eng_campbell_curve;

typedef struct {
	int npoints;
	double *sweep; /* npoints values: rpm (rev/min) or wob (N) */
	int ncurves;
	eng_campbell_curve *curves;
} eng_campbell;

void eng_campbell_free(eng_campbell *c);

typedef enum { ENG_SWEEP_RPM = 0, ENG_SWEEP_WOB = 1 } eng_sweep;

/* Lateral frequencies over a sweep of rpm or WOB (the other from p), each curve one mode:
 * points are matched to curves by the modal assurance criterion of the mode shapes (sampled
 * at p->shape_points) weighted with frequency continuity (Hungarian-free greedy on the
 * largest MAC). *out: new, caller frees with eng_campbell_free. */
int eng_campbell_lateral(const eng_model *m, const eng_lateral_params *p, eng_sweep what,
			 const double *values, int nvalues, const eng_control *ctl, eng_campbell **out);

/* ---- Whirl orbits (sec. 4.2.8, eq. 4.17, Fig. 4.13-4.14) --------------------------------
 * The 16-state transfer matrix of eq. 4.17 carries X = Xc cos(Omega t) + Xs sin(Omega t) and
 * Y = Yc cos + Ys sin. In the complex coordinate z = X + iY this is
 *   z = a exp(i Omega t) + b exp(-i Omega t),
 *   a = (Xc + Ys + i (Yc - Xs))/2, b = (Xc - Ys + i (Yc + Xs))/2,
 * one whirl of frequency +Omega and one of -Omega: the 16-state problem splits exactly into
 * the forward and the backward chain (lateral.h, top), each solved by the IDSM core. */
typedef struct {
	double rpm; /* rotation speed of the string, rev/min */
	double wob; /* N */
	eng_axial_load axial_load;
	double whirl_hz;       /* Omega / 2 pi, signed; the bit centre's orbit frequency */
	double xc, xs, yc, ys; /* bit centre orbit: X = xc cos + xs sin, Y = yc cos + ys sin (m);
				  the thesis' circle of radius r is xc = ys = r */
	double unbalance;      /* M_b e_r, kg m: a force M_b e_r spin^2 rotating with the string
				  at the bit (synchronous forward whirl), bit free */
	double duration;       /* s, > 0 */
	int nsamples;	       /* time samples, >= 2 */
	unsigned flags;	       /* ENG_UNDAMPED to drop the stabilizers' damping */
} eng_orbit_params;

typedef struct {
	double at_m;
	double *x_m, *y_m; /* nsamples */
} eng_orbit;

typedef struct {
	int norbits, nsamples;
	double *time_s;
	eng_orbit *orbits;
} eng_orbit_result;

void eng_orbit_result_free(eng_orbit_result *r);

/* Whirl orbits at the points at[0..nat-1] (m from the top) from the prescribed bit orbit
 * (bit displacement imposed, bit moment free) superposed with the unbalance response (bit
 * free): x/y time series. *out: new, caller frees. Errors: ENG_EINVAL, ENG_EUNSUPPORTED
 * (the bit's lateral displacement is fixed by the model), ENG_ESING (the bit orbit is
 * imposed at a frequency where the bit cannot move), core errors. */
int eng_whirl_orbits(const eng_model *m, const eng_orbit_params *p, const double *at, int nat,
		     const eng_control *ctl, eng_orbit_result **out);

/* ---- Buckling (sec. 4.3, App. D) -------------------------------------------------------- */
typedef struct {
	int loads;		   /* critical loads wanted, >= 1 */
	double max_load;	   /* N; <= 0: the first `loads` */
	eng_axial_load axial_load; /* uniform: P = WOB all along; distributed: relieved upward */
	int top_follows_wob;	   /* eq. 4.21: the top section's length makes the string's buoyed
				      weight equal the WOB (distributed load implied) */
	int shape_points;	   /* >= 2 */
	double rtol;		   /* <= 0: 1e-10 */
} eng_buckling_params;

typedef struct {
	int index;
	double load_n;	     /* WOB at the bit, N */
	double top_length_m; /* eq. 4.21: the top section's length at this load (else its own) */
	int npoints;
	double *at_m, *value; /* the buckled shape (lateral displacement, max |value| = 1) */
} eng_buckling_mode;

typedef struct {
	int nloads;
	eng_buckling_mode *loads;
	int count_below_max; /* WW count of critical loads below max_load (when given) */
} eng_buckling_result;

void eng_buckling_result_free(eng_buckling_result *r);

/* Critical loads (WOB) of the BHA, ascending, none missed (WW count of negative pivots as the
 * load grows: the beam-column's dD/dP = -int w'^2 is negative semi-definite), with their
 * buckled shapes. eq. 4.21 (top_follows_wob) needs a clamped, free or guided top (the count
 * is then monotone in the WOB, lat_buckling.c). *out: new, caller frees. Errors: ENG_EINVAL,
 * ENG_ERANGE (loads > 64, or no `loads` critical loads below 1e10 N), ENG_EUNSUPPORTED
 * (eq. 4.21 with a pinned or spring top), core errors. */
int eng_buckling(const eng_model *m, const eng_buckling_params *p, const eng_control *ctl,
		 eng_buckling_result **out);

#endif
