/* engine/response.h: forced response of a chain (sec. 2.5.5-2.5.9, 3.2.5-3.2.7, 3.3): the
 * frequency response matrix H = D_g^-1 (eq. 2.21), transfer functions to displacement,
 * velocity, acceleration or internal force, the time response to an arbitrary excitation
 * through the FFT (eq. 2.29-2.30) with the steps chosen and verified, force identification
 * (eq. 2.34), shock-absorber evaluation and design (sec. 3.2.7) and the bit seen from a
 * sensor (eq. 3.9-3.11).
 *
 * Field-generic: the response functions take an eng_rsp_system, a chain (any field) whose
 * response points are masters, plus how that field recovers an internal force from nodal
 * displacements. eng_rsp_bar_system() wires the axial and torsional chains of bar.h; a
 * lateral chain plugs in with its own internal-force function.
 *
 * Conventions (DESIGN 5.5): time-harmonic e^{i w t}; displacements down the string; an
 * external force positive downward (torque in the sense of rotation); internal axial force
 * positive in tension; internal torque positive when the string above drives the string
 * below in the sense of rotation. Not thread-safe on one system (the chain's workspace);
 * distinct systems are. */
#ifndef ENG_RESPONSE_H
#define ENG_RESPONSE_H

#include "idsm.h"
#include "limits.h"

/* Its caps (ENG_RSP_MAX_FFT, _DOUBLINGS, _HARMONICS, _CANDIDATES, ENG_RSP_CACHE_*) are in limits.h. */

typedef enum {
	ENG_QTY_DISPLACEMENT, /* m (rad) */
	ENG_QTY_VELOCITY,     /* m/s (rad/s) */
	ENG_QTY_ACCELERATION, /* m/s2 (rad/s2) */
	ENG_QTY_FORCE	      /* internal force N (torque N m) at the point */
} eng_quantity;

/* Internal force (the field's own kind: axial force, torque, shear...) at node `node`, dof
 * `dof`, from the nodal displacements u (nnodes*nd, node-major) at omega. Taken in the element
 * below the node; at the last node, in the element above it. */
typedef int (*eng_internal_force_fn)(const void *ctx, const eng_chain *c, double omega, unsigned flags,
				     const eng_cplx *u, int node, int dof, eng_cplx *force);

/* A chain seen by the response functions. Plain data; every pointer is borrowed. */
typedef struct {
	eng_chain *chain;		      /* the field's chain; response points are masters */
	unsigned flags;			      /* 0 (damped) or ENG_UNDAMPED */
	eng_internal_force_fn internal_force; /* NULL: ENG_QTY_FORCE is unsupported */
	const void *force_ctx;		      /* passed to internal_force */
} eng_rsp_system;

/* A point of the chain: a node and one of its dofs. */
typedef struct {
	int node;
	int dof;
} eng_rsp_point;

/* The system of an axial or torsional chain built by eng_bar_chain_alloc from model m (both
 * borrowed and kept alive by the caller while the system is used). */
eng_rsp_system eng_rsp_bar_system(eng_chain *c, const eng_model *m, eng_field field);

/* Index k of (node, dof) in the restrained matrix, or -1 when it is not a free master dof. */
int eng_rsp_master_index(const eng_chain *c, eng_rsp_point p);

/* eq. 2.21: the FRF matrix H(omega) = D_g(omega)^-1 at the masters, order x order
 * column-major (order = eng_chain_order). Errors: ENG_ESING at a pole or a rigid-body
 * frequency (omega = 0 with nothing holding the string), ENG_ENOMEM. */
int eng_rsp_frf_matrix(const eng_rsp_system *s, double omega, eng_cplx *H);

/* One transfer function at omega (rad/s): the quantity q at `out` per unit harmonic external
 * force at `in` (a master). Displacement, velocity and acceleration at a master output come
 * from eq. 2.21; at any other node, and the internal force, from the full nodal response
 * (eng_chain_solve). Errors as eng_rsp_frf_matrix; ENG_EINVAL for a point that is not a
 * free dof, ENG_EUNSUPPORTED for ENG_QTY_FORCE without an internal-force function. */
int eng_rsp_frf(const eng_rsp_system *s, eng_rsp_point in, eng_rsp_point out, eng_quantity q, double omega,
		eng_cplx *h);

/* The transfer function over a grid of n frequencies freq_hz[] (Hz): h[] written. ctl may be
 * NULL; progress is reported. */
int eng_rsp_frequency(const eng_rsp_system *s, eng_rsp_point in, eng_rsp_point out, eng_quantity q,
		      const double *freq_hz, int n, const eng_control *ctl, eng_cplx *h);

/* ---- Excitations (sec. 3.2.5) -------------------------------------------------------- */
typedef enum {
	ENG_EXC_SINE,	   /* amplitude sin(2 pi f (t - start) + phase) */
	ENG_EXC_TRIANGLE,  /* triangle wave of amplitude and frequency: 0 at start, rising first */
	ENG_EXC_PULSE,	   /* rectangular: amplitude for start <= t < start + duration */
	ENG_EXC_HARMONICS, /* sum_j a_j sin(2 pi order_j f (t - start) + phase_j); f: rotation */
	ENG_EXC_SERIES	   /* samples at sample_dt from start, linear between, 0 after the last */
} eng_exc_kind;

typedef struct {
	eng_exc_kind kind;
	double amplitude; /* N (N m); sine, triangle, pulse */
	double frequency; /* Hz; sine, triangle; harmonics: the rotation frequency */
	double phase;	  /* rad; sine */
	double start;	  /* s; every excitation is 0 before start (zero initial conditions) */
	double duration;  /* s; pulse width (> 0); others: how long it acts (<= 0: to the end) */
	int nharmonics;	  /* harmonics: 1..ENG_RSP_MAX_HARMONICS */
	double order[ENG_RSP_MAX_HARMONICS]; /* multiples of frequency (3 for a tricone bit) */
	double harmonic_amplitude[ENG_RSP_MAX_HARMONICS];
	double harmonic_phase[ENG_RSP_MAX_HARMONICS];
	int nsamples;	       /* series */
	const double *samples; /* series, borrowed */
	double sample_dt;      /* series, s */
} eng_excitation;

/* ENG_OK when the excitation is well formed (finite, positive frequencies and steps...). */
int eng_exc_check(const eng_excitation *e);
/* The excitation at time t. */
double eng_exc_value(const eng_excitation *e, double t);
/* The highest frequency (Hz) the excitation's steps must resolve: the sine's, the 9th
 * harmonic of a triangle (its amplitude falls as 1/n^2), the highest harmonic, 8/width for a
 * pulse, the series' Nyquist frequency. */
double eng_exc_bandwidth(const eng_excitation *e);

/* ---- Time response through the FFT (eq. 2.29-2.30) ---------------------------------- */
typedef struct {
	double t_end;	/* s: the output window is [0, t_end], > 0 */
	double dt;	/* s: output step; <= 0: min(t_end / 1000, 1 / (20 bandwidth)) */
	double tol;	/* relative RMS tolerance of the convergence checks; <= 0: 1e-3 */
	size_t max_fft; /* largest FFT length; 0: ENG_RSP_MAX_FFT */
} eng_time_params;

typedef struct {
	int n; /* output samples, t_k = k dt for k < n */
	double *time_s;
	double *value;
	double dt;		/* output step (s) */
	double dt_fft;		/* step of the transfer functions' grid (s): band 1 / (2 dt_fft) */
	double df_hz;		/* frequency step of the FFT: 1 / period */
	double period;		/* padded period nfft dt_fft (s) >= t_end + decay_time */
	size_t nfft;		/* length of the transfer functions' grid: nfft / 2 + 1 frequencies */
	double decay_time;	/* s after which the impulse response stays below tol of its peak */
	double err_period;	/* relative RMS change of the output when the period is doubled */
	double err_step;	/* relative RMS change when the FFT step is halved */
	size_t frf_evaluations; /* transfer functions evaluated: decay search, base and checks, each
				   frequency once (grids that share frequencies reuse them) */
	double dt_force;	/* step of the force's samples (s): dt_fft / 2^m = dt / 2^k */
} eng_time_result;

void eng_time_result_free(eng_time_result *r);

/* The response x(t) = ifft[H(w) F(w)] (eq. 2.30) of quantity q at `out` to the excitation at
 * `in`, from rest. The force is sampled at a step dt_force with each sample its exact
 * average over the sample's cell (from the force's integral: a pulse's jumps cost
 * O(dt_force^2)), over the window, then continued past it tapered to 0 by cos^2 over 4
 * periods of the bandwidth (at most t_end) and zero-padded (causality: later force cannot
 * change the window's response; the smooth taper leaves no jump whose band-limited ringing
 * reaches back into the window). The transfer functions are evaluated only up to a band
 * 1 / (2 dt_fft), first 8x the excitation's bandwidth (dt_fft = dt_force 2^m), and F H is
 * zero above it (the trigonometric interpolation of the band-limited response onto the
 * output step). The period is made longer than t_end plus the taper plus the decay time
 * of the impulse response (so the wrap-around of the circular convolution is below tol),
 * then the period is doubled and the step (dt_fft and dt_force together: the band doubled)
 * halved until each changes the output by less than tol (relative RMS over the window); the
 * result is the step-halved response of the last check (err_step: its change from the
 * coarser one).
 * *out: new result, caller frees with eng_time_result_free.
 * Errors: ENG_EINVAL (bad parameters), ENG_ESING (H(0) infinite: a string held by nothing),
 * ENG_EMAXITER (not converged within max_fft: too little damping for the window),
 * ENG_ECANCEL, ENG_ETIME, ENG_ENOMEM. */
int eng_rsp_time(const eng_rsp_system *s, eng_rsp_point in, eng_rsp_point out, eng_quantity q,
		 const eng_excitation *exc, const eng_time_params *p, const eng_control *ctl,
		 eng_time_result **res);

/* The displacement record from a motion record of kind q, integrated in time from rest
 * (the trapezoidal rule, Newmark's average acceleration for an acceleration record:
 * v' = v + dt (a + a')/2, x' = x + dt v + dt^2 (a + a')/4). Integrating in time, not by
 * 1/(i w) in the frequency domain, keeps the low frequencies of a record that does not end
 * at rest; a sensor bias integrates into a drift, so remove it first. out may be in. */
int eng_rsp_displacement_from(eng_quantity q, int n, double dt, const double *in, double *out);

/* eq. 2.34: the external forces at the masters from their measured motion: f(t) =
 * ifft[D_g(w) X(w)]. The chain's masters must be exactly the npts points (its order == npts).
 * x[i]: n samples at step dt of the motion of pts[i], of kind q (displacement, velocity or
 * acceleration, integrated from rest by eng_rsp_displacement_from). The records should start
 * at rest; they are zero-padded to twice their length, so the last travel time of the
 * substructures' waves before the end is unreliable unless the motion has ended. f[i]: caller arrays of n
 * samples, written. Errors: ENG_EINVAL, ENG_ESING, ENG_ENOMEM, ENG_ECANCEL, ENG_ETIME. */
int eng_rsp_identify_forces(const eng_rsp_system *s, int npts, const eng_rsp_point *pts, eng_quantity q,
			    int n, double dt, const double *const *x, const eng_control *ctl,
			    double *const *f);

/* ---- Shock absorber (sec. 3.2.7) ----------------------------------------------------- */
typedef struct {
	char name[64];
	double stiffness; /* N/m (torsional field: N m/rad), > 0 and finite */
	double damping;	  /* N s/m (N m s/rad), >= 0 */
	double at;	  /* m from the top; < 0: directly above the bit */
} eng_shock_candidate;

/* What a string does at the bit over a band of frequencies. */
typedef struct {
	double peak_displacement;		    /* max |x_b| per unit bit force over the band (m/N) */
	double rms_displacement;		    /* RMS of |x_b| over the band (m/N) */
	double peak_force;			    /* max |F_b| per unit bit displacement (N/m) */
	double rms_force;			    /* RMS of |F_b| over the band (N/m) */
	double peak_displacement_hz, peak_force_hz; /* where the maxima are */
} eng_shock_band;

typedef struct {
	eng_shock_band with, without;
	double displacement_ratio_peak; /* with.peak_displacement / without.peak_displacement */
	double displacement_ratio_rms;	/* band-averaged amplification of the bit displacement */
	double force_ratio_peak;	/* with.peak_force / without.peak_force (< 1: reduced) */
	double force_ratio_rms;		/* band-averaged ratio of the bit force */
	double first_frequency_hz;	/* first natural frequency with the sub (undamped) */
	double first_frequency_without_hz;
} eng_shock_summary;

typedef struct {
	eng_field field; /* ENG_FIELD_AXIAL (thesis) or ENG_FIELD_TORSIONAL */
	int ncandidates; /* 0..ENG_RSP_MAX_CANDIDATES */
	const eng_shock_candidate *candidates;
	int nfreq; /* transfer-function grid; may be 0 */
	const double *freq_hz;
	double rpm_min, rpm_max; /* operating band; rpm_max <= 0: no summary */
	double order;		 /* excitation order (3 for a tricone bit); <= 0: 1 */
	int band_points;	 /* samples of the band; <= 0: 200 */
} eng_shock_params;

typedef struct {
	char name[64]; /* "none" for the string without a sub */
	double stiffness, damping, at;
	double *bit_displacement;  /* nfreq: |x_b / F_b| under a constant bit force (m/N) */
	double *bit_force;	   /* nfreq: |F_b / x_b| under a constant bit displacement (N/m) */
	eng_shock_summary summary; /* when the band is given */
} eng_shock_case;

typedef struct {
	int nfreq;
	double *frequency_hz;
	double band_lo_hz, band_hi_hz; /* order * rpm / 60 */
	int ncases;		       /* 1 + ncandidates; cases[0] is the string without a sub */
	eng_shock_case *cases;
} eng_shock_result;

void eng_shock_result_free(eng_shock_result *r);

/* The model with the candidate sub added (components copied into *comps, which the caller
 * frees; the rest of *out borrows m). cand NULL: a plain copy. */
int eng_shock_model_alloc(const eng_model *m, eng_field field, const eng_shock_candidate *cand,
			  eng_model *out, eng_component **comps);

/* The band metrics of model m (with whatever subs it has) between lo_hz and hi_hz, from npts
 * samples; each maximum is then refined by Brent's method between its neighbours. */
int eng_shock_band_eval(const eng_model *m, eng_field field, double lo_hz, double hi_hz, int npts,
			const eng_control *ctl, eng_shock_band *out);

/* Fig. 3.8-3.9 and the band summary for each candidate against the string without it.
 * *out: new result, caller frees with eng_shock_result_free. */
int eng_shock_evaluate(const eng_model *m, const eng_shock_params *p, const eng_control *ctl,
		       eng_shock_result **out);

typedef struct {
	eng_field field;
	double k_min, k_max;		/* N/m stiffness range, 0 < k_min < k_max */
	double c_min, c_max;		/* N s/m damping range; c_min == c_max: damping fixed (1-D search) */
	double at;			/* < 0: directly above the bit */
	double rpm_min, rpm_max, order; /* operating band as in eng_shock_params */
	int band_points;		/* <= 0: 200 */
	double max_displacement_ratio;	/* limit on displacement_ratio_peak, > 0 */
	int grid;			/* bracketing grid per dimension; <= 0: 16 (1-D) / 8 (damping) */
	double rtol;			/* relative tolerance on the stiffness and damping; <= 0: 1e-3 */
} eng_shock_design_params;

typedef struct {
	int feasible; /* some stiffness in range meets the displacement limit */
	double stiffness, damping;
	eng_shock_summary summary; /* at the optimum (or, infeasible, at the least amplification) */
	int evaluations;	   /* band evaluations spent */
} eng_shock_design_result;

/* Design mode: the stiffness (and damping when c_min < c_max) in range minimising the
 * band-averaged bit force (force_ratio_rms) subject to displacement_ratio_peak <= the limit.
 * 1-D: a log-spaced grid brackets every local minimum and every crossing of the limit; each is
 * refined (Brent minimisation inside a feasible bracket, Brent root on the limit), and the
 * best feasible candidate wins. 2-D: the same 1-D search nested inside a bracketed Brent
 * search over log damping. Errors: ENG_EINVAL, ENG_ECANCEL, ENG_ETIME, ENG_ENOMEM. */
int eng_shock_design(const eng_model *m, const eng_shock_design_params *p, const eng_control *ctl,
		     eng_shock_design_result *out);

/* ---- The bit seen from a sensor (sec. 3.2.6, eq. 3.9-3.11) --------------------------- */

/* The chain of the string below a sensor at sensor_at (m from the top): the part between the
 * sensor and the bit, free at the sensor, its masters the sensor (node 0) and the bit. Its
 * restrained matrix is [D_g^r] of eq. 3.9 without the (uncertain) part above the sensor.
 * *out: new chain, caller frees. Errors: ENG_EINVAL, ENG_ENOMEM. */
int eng_surface_bar_chain_alloc(const eng_model *m, eng_field field, double sensor_at, eng_chain **out);

typedef struct {
	int n;			  /* samples */
	double dt;		  /* s */
	const double *force;	  /* internal force (tension, N) or transmitted torque (N m) at the sensor */
	const double *motion;	  /* displacement (m, rad), velocity or acceleration at the sensor */
	eng_quantity motion_kind; /* ENG_QTY_DISPLACEMENT, _VELOCITY or _ACCELERATION */
} eng_surface_signals;

typedef struct {
	int n;
	double *time_s;
	double *bit_force;	  /* external force (torque) on the bit, positive down (rotation) */
	double *bit_displacement; /* m (rad) */
	size_t nfft;
	double df_hz;
	size_t frf_evaluations; /* exact evaluations of A..D (eng_surface_coef_build) */
	size_t coef_step;	/* FFT bins between exact evaluations (1: every bin) */
	double coef_error[4];	/* checked interpolation error of A, B, C, D (their units) */
} eng_surface_result;

/* eq. 3.10's A(w), B(w), C(w), D(w) on the FFT grid w_j = j dw, j < n, from exact
 * evaluations every `step` bins and cubic interpolation between them.
 *
 * Why interpolation is safe: A..D are the entries of the transfer matrix from the sensor's
 * state to the bit's (eq. 3.10 is eq. 3.9 solved for the bit), a product of element transfer
 * matrices (eq. 2.16: cos kL, sin kL / (EA k), EA k sin kL with k^2 = (rho A w^2 - i w c) / EA)
 * and of the polynomials of masses, springs and dashpots at the nodes. They have no poles on
 * the real axis (the clamped-clamped poles of D_g cancel in the ratios) and vary on the scale
 * 1 / tau in w, tau the wave travel time from the sensor to the bit (their exponential type),
 * while the bins are 2 pi / (nfft dt) apart with nfft dt, twice the record, thousands of tau
 * for a log: a step of many bins is still a small fraction of 1 / tau.
 *
 * The error bound: on a panel [w_i, w_i + h] the cubic through w_i - h .. w_i + 2h errs by
 * f4(xi) p(x) h^4 / 24, f4 the 4th derivative and |p(x)| = |(x+1) x (x-1) (x-2)| <= 9/16 with
 * its maximum at the panel's middle (Cauchy's remainder). The grid is refined by halving from
 * 64 panels over the band: at each level the exact value at every panel's middle (the next
 * level's new nodes) is compared with the cubic; once the largest discrepancy of each entry is
 * within tol of that entry's largest magnitude, the finer grid (the middles included) is used.
 * Its error is 1/16 of the checked one wherever f4 varies by less than 16x across a panel;
 * the checked value itself (err[]) is reported as the bound. When no level passes before a
 * step of 1, every bin is exact (err 0).
 * Errors: ENG_EINVAL, ENG_ESING (A..D infinite: dsb = 0), ENG_ENOMEM, ENG_ECANCEL, ENG_ETIME. */
typedef struct {
	double dw;	    /* rad/s between bins */
	size_t n;	    /* bins j = 0..n-1 */
	size_t step;	    /* bins between nodes (a power of 2) */
	size_t nnodes;	    /* nodes i = 0..nnodes-1 at j = i step (two past bin n-1: the cubic) */
	eng_cplx *node;	    /* 4 nnodes: entry e (A, B, C, D) of node i at node[4 i + e] */
	double scale[4];    /* max |A|, |B|, |C|, |D| over the nodes */
	double err[4];	    /* checked interpolation error of each (0 when every bin is exact) */
	size_t evaluations; /* exact evaluations spent */
} eng_surface_coef;

/* Relative tolerance of the interpolated A..D (eng_surface_identify): 1e-7 of each one's
 * largest magnitude, below the resolution of a 24-bit recorder (6e-8 of full scale) and far
 * below the 1e-3..1e-4 accuracy of field load cells and displacement sensors. */
#define ENG_SURF_COEF_TOL 1e-7

int eng_surface_coef_build(eng_chain *below, double dw, size_t n, double tol, const eng_control *ctl,
			   eng_surface_coef *c);
/* A..D at bin j < c->n into abcd[0..3]. */
void eng_surface_coef_at(const eng_surface_coef *c, size_t j, eng_cplx *abcd);
/* A..D exactly at omega (rad/s) from the chain below the sensor (the reference the
 * interpolation is checked against). Errors: ENG_ESING, the chain's. */
int eng_surface_coef_exact(eng_chain *below, double omega, eng_cplx *abcd);
void eng_surface_coef_free(eng_surface_coef *c);

void eng_surface_result_free(eng_surface_result *r);

/* eq. 3.10-3.11: x_b = ifft[A X_m + B F_m], f_b = ifft[C X_m + D F_m], with A..D from the
 * 2x2 restrained matrix of `below` (eng_surface_bar_chain_alloc), interpolated between exact
 * evaluations to a relative ENG_SURF_COEF_TOL (eng_surface_coef_build), F_m the force the part
 * above applies at the sensor (-tension; +torque). field selects that sign. Records start at
 * rest (velocity and acceleration are integrated from rest, eng_rsp_displacement_from) and
 * are zero-padded to twice their length: the bit state in the last wave travel time from the
 * bit to the sensor before the record's end needs data after it and is unreliable.
 * *out: new result, caller frees. Errors: ENG_EINVAL, ENG_ESING, ENG_ENOMEM, ENG_ECANCEL. */
int eng_surface_identify(eng_chain *below, eng_field field, const eng_surface_signals *in,
			 const eng_control *ctl, eng_surface_result **out);

#endif
