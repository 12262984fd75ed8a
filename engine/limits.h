/* engine/limits.h: every cap the engine puts on input-driven work, memory and iteration, one
 * line each saying why (the habit of SQLite's sqliteLimit.h and api/limits.h). Included by
 * the module headers that name a cap in their contracts and by the files that enforce one;
 * a request past a cap is ENG_ERANGE (or ENG_EMAXITER for an iteration), never a crash.
 * Sampling rules and defaults that are not caps stay with their module. */
#ifndef ENG_LIMITS_H
#define ENG_LIMITS_H

#include <stddef.h>

/* ==== Finite element BHA and its whirl (fem3d.c, whirl_fem.c, hht.c) ================= */

/* Nodes of one beam model: 24k dofs, band matrices of ~7 MB, HHT steps of ~10 ms. */
#define ENG_FEM3D_MAX_NODES 4001
/* HHT steps of one whirl run: a few minutes of CPU at the largest mesh. */
#define ENG_WHIRL_FEM_MAX_STEPS 4000000L
/* Newton iterations per HHT step of a whirl run (the integrator's default is 8): past them the
 * step is retried at a quarter of its size, which is what converges near the contact's
 * stick-slip transitions (hht.h). */
#define ENG_WHIRL_FEM_MAX_NEWTON 12
/* Default cap on attempted HHT steps (eng_hht_opts_default); a caller that can size its run
 * sets its own (whirl_fem.c: ENG_WHIRL_FEM_MAX_STEPS). */
#define ENG_HHT_DEFAULT_MAX_STEPS 10000000L
/* Default Newton iterations per HHT step: a step that needs more is retried smaller (hht.c). */
#define ENG_HHT_DEFAULT_MAX_NEWTON 8

/* ==== Integrators (ode.c) ============================================================ */

/* Default cap on attempted RKF45 steps (eng_ode_opts_default): seconds of CPU for a few states
 * (the lumped whirl's ENG_WHIRL_MAX_STEPS, twice as many, take about 10 s). */
#define ENG_ODE_DEFAULT_MAX_STEPS 10000000L

/* ==== Bit whirl: kinematics, lumped model (whirl_kin.c, whirl_lumped.c) ============== */

/* Paths in one kinematics result: bits carry fewer than 100 cutters. */
#define ENG_WHIRL_MAX_CUTTERS 256
/* Samples per kinematics path. */
#define ENG_WHIRL_MAX_POINTS 200001
/* Cutters x points of one kinematics result: 8 doubles each, 128 MB at most. */
#define ENG_WHIRL_MAX_PATH_SAMPLES 2000000L
/* Stored samples of a whirl simulation, lumped or FE (time, x, y: 4.8 MB). */
#define ENG_WHIRL_MAX_SAMPLES 200001
/* RKF45 steps of one lumped simulation: about 10 s of CPU. */
#define ENG_WHIRL_MAX_STEPS 20000000L
/* Values in one sweep (each a simulation), and bisection steps of a critical friction. */
#define ENG_WHIRL_MAX_SWEEP 1000

/* ==== Lateral analyses of the BHA (lat_whirl.c, lat_campbell.c) ====================== */

/* Positions along the string whose orbits one request asks for: bounds the work and the result. */
#define ENG_ORBIT_MAX_POINTS 1000
/* Time samples per orbit: bounds the work and the result of one orbit. */
#define ENG_ORBIT_MAX_SAMPLES 100000
/* Sweep points of a Campbell diagram: a plotted curve needs far fewer. */
#define ENG_CAMPBELL_MAX_POINTS 10000
/* Critical speeds of one call (critical.c): 40 modes x 2 directions x 20 orders is 1600;
 * the cap bounds the result and the bisections (about 35 counts each). */
#define ENG_CRITICAL_MAX_SPEEDS 4096
#define ENG_CRITICAL_MAX_SAMPLES 10000 /* rpm samples of the count: as a Campbell sweep */

/* ==== Forced response and shock subs (response.c, shock.c) =========================== */

/* FFT length of a time response: 4M samples, 64 MB of complex work, ~1 s of FRFs. */
#define ENG_RSP_MAX_FFT ((size_t)1 << 22)
/* Convergence doublings of the period or the step of a time response. */
#define ENG_RSP_MAX_DOUBLINGS 12
/* Terms of a sum-of-harmonics excitation: sizes the fixed arrays of eng_excitation (response.h). */
#define ENG_RSP_MAX_HARMONICS 32
/* Shock-sub candidates evaluated in one call. */
#define ENG_RSP_MAX_CANDIDATES 64
/* Transfer-function grids eng_rsp_time reuses between calls on one system. */
#define ENG_RSP_CACHE_GRIDS 2
/* Largest transfer-function grid kept: 16 MB of complex per slot. */
#define ENG_RSP_CACHE_POINTS ((size_t)1 << 20)
/* Iterations of one Brent search of the shock-sub design (it converges in ~30). */
#define ENG_SHOCK_MAX_BRENT 100

/* ==== Signal processing (fft.c, filter.c, spectrum.c) ================================ */

/* Distinct (kind, n) FFT plans kept; older ones are replaced round-robin. */
#define ENG_FFT_CACHE_PLANS 32
/* Butterworth order: beyond it the bilinear sections lose digits at low cutoffs. */
#define ENG_BUTTER_MAX_ORDER 12
/* Points of one Welch segment: 10^6 resolve 0.1 Hz at 100 kHz, finer than any log needs, and
 * keep a segment's workspaces (window, FFT) near 40 MB. */
#define ENG_WELCH_MAX_SEGMENT 1000000

/* ==== Chains of exact elements and their mode recovery (idsm.c, bar.c, beam.c, lateral.c) */

/* Dofs per node of a chain: the 8x8 state of eq. 4.7 has 4 dofs per node; sizes the
 * fixed per-node arrays of idsm.c. */
#define ENG_MAX_ND 8
/* Bisection/secant steps per root: 2^-200 would be far past need (idsm.c). */
#define ENG_IDSM_MAX_ROOT_ITER 200
/* Upper bound search for a root: 1 rad/s * 2^80 is past any physics (idsm.c). */
#define ENG_IDSM_MAX_BRACKET_DOUBLINGS 80
/* rad/s: no drillstring analysis asks above this (idsm.c). */
#define ENG_IDSM_OMEGA_CEILING 1e9
/* Retries of an axial/torsional mode recovery at an element pole (bar.c, eng_modal_bar). */
#define ENG_BAR_MAX_POLE_SPLITS 8
/* 2^40 pieces of a beam element: beyond any physical element (beam.c, lateral.h). */
#define ENG_BEAM_MAX_DOUBLINGS 40
/* Sub-elements per segment for a distributed load: tol 0.005 needs at most 200 over the
 * whole string (lateral.c). */
#define ENG_LAT_MAX_SUB 400
/* Retries of a lateral mode recovery at an element pole (lateral.c). */
#define ENG_LAT_MAX_POLE_SPLITS 8

/* ==== Lateral buckling (lat_buckling.c) ============================================== */

/* Critical loads per buckling request: beyond any design use. */
#define ENG_BUCK_MAX_LOADS 64
/* Bisection steps per critical load: 2^-200 is far past any rtol. */
#define ENG_BUCK_MAX_BISECT 200
/* Bracket growth from the lightest feasible WOB. */
#define ENG_BUCK_MAX_DOUBLINGS 60
/* N: no drill collar carries this. */
#define ENG_BUCK_LOAD_CEILING 1e10

/* ==== Whirl identification from logs (whirlid.c, stats.c) =========================== */

/* Contact sensors around a bit gauge; 8 in sec. 7.5. */
#define ENG_WHIRLID_MAX_SENSORS 64
/* Points of a calibration table (Fig. 7.1). */
#define ENG_WHIRLID_MAX_CALIBRATION 1024
/* Windows along one log. */
#define ENG_WHIRLID_MAX_WINDOWS 1000
/* Points of a returned time series. */
#define ENG_WHIRLID_MAX_TRACE 100000
/* A shorter log holds no whirl cycle worth fitting (a floor, not a cap). */
#define ENG_WHIRLID_MIN_SAMPLES 64
/* Size of the caller's reason buffer that suffices. */
#define ENG_WHIRLID_REASON 256
/* Values sampled to bracket the median of a long array: the bracket then holds ~1/64 of it
 * (stats.c). */
#define ENG_MEDIAN_SAMPLE 4096

/* ==== Torsional stick-slip (stickslip.c) ============================================= */

/* Cells along the string: 2 doubles + 6 node values each, ~130 MB at the cap; far beyond any
 * accuracy a survey supports. */
#define ENG_SS_MAX_CELLS 2000000L
/* Time steps of one run: a deadline guard, ~hours of CPU. */
#define ENG_SS_MAX_STEPS 2000000000L
/* Output samples: 5 series x 8 MB of JSON-bound doubles. */
#define ENG_SS_MAX_SAMPLES 1000000L
/* Bit-angle history steps for the RGD delay (16 MB each for angle and axial position); a
 * longer stall clips the depth of cut. */
#define ENG_SS_MAX_HISTORY (1L << 21)
/* Stability: modes tracked by Newton continuation. */
#define ENG_SS_MAX_MODES 32
/* Stability: overdamped (real) roots kept beside the oscillatory modes; the drive's integral
 * action and a heavily damped end each turn at most a pair of the lowest modes real. */
#define ENG_SS_MAX_OVERDAMPED 4
/* The relative speed perturbation of a steady start: it probes the linear stability about the
 * steady state, which past half the speed says nothing about the response. */
#define ENG_SS_MAX_PERTURBATION 0.5

#endif
