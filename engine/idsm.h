/* engine/idsm.h: the improved dynamic stiffness method (chapter 2) on a chain of exact
 * elements: exact condensation to master nodes, the restrained matrix D(w), Wittrick-Williams
 * counting, root refinement, mode shapes and modal mass. Field-independent: axial and
 * torsional chains (bar.h), lateral and buckling chains build on the same core.
 *
 * A chain has nnodes nodes along the string, nd degrees of freedom per node, and nnodes-1
 * two-node elements (element i joins node i and i+1; a zero-length element is a lumped
 * spring between coincident nodes). Nodal terms (lumped mass, spring to ground) add an
 * nd x nd block at a node. Dofs may be fixed. Master nodes are kept in the restrained
 * matrix; the others are condensed exactly (Schur complements, eq. 2.15-2.19 without the
 * transfer-matrix products that lose digits on long sections, DESIGN 3.1).
 *
 * The eigen-parameter is called omega (rad/s): a buckling chain uses the axial load instead;
 * the core only needs that every element matrix be Hermitian for real omega when undamped,
 * and that -dD/d(omega) be positive semi-definite (Wittrick-Williams). */
#ifndef ENG_IDSM_H
#define ENG_IDSM_H

#include "eng.h"
#include "limits.h" /* ENG_MAX_ND and the root-search caps */


/* Flags passed to element and nodal functions. */
enum {
	ENG_UNDAMPED = 1u << 0, /* ignore all damping (natural frequencies, WW counting) */
	ENG_WANT_J0 = 1u << 1   /* the caller needs the clamped-clamped count */
};

/* Exact dynamic stiffness of a two-node element at omega.
 * D:  (2nd) x (2nd), column-major, dofs ordered [left node, right node]; always written.
 * dD: when non-NULL, dD/d(omega), same layout.
 * j0: when non-NULL, the number of natural frequencies of the element with both ends clamped
 *     that lie strictly below omega (the Wittrick-Williams J0 of the element).
 * Returns ENG_OK, or ENG_ESING when omega is (numerically) a clamped-clamped frequency. */
typedef int (*eng_element_dsm_fn)(const void *data, double omega, unsigned flags, eng_cplx *D,
				  eng_cplx *dD, int *j0);

/* Response at local coordinate x in [0, length] of the element, from its end displacements
 * u (2nd values, the element's dof order) at omega: out[0..nd-1], the node-type quantities
 * (displacement, rotation...) at x. NULL when the element has no interior (a spring). */
typedef int (*eng_element_shape_fn)(const void *data, double omega, unsigned flags, double x,
				    const eng_cplx *u, eng_cplx *out);

/* nd x nd nodal term and its omega derivative (dK may be NULL). */
typedef int (*eng_nodal_fn)(const void *data, double omega, unsigned flags, eng_cplx *K,
			    eng_cplx *dK);

typedef struct eng_chain eng_chain; /* opaque */

/* A new chain of nnodes nodes with nd dofs each; caller frees with eng_chain_free.
 * Returns NULL on allocation failure or nd outside 1..ENG_MAX_ND. */
eng_chain *eng_chain_alloc(int nd, int nnodes);
void eng_chain_free(eng_chain *c);

int eng_chain_nd(const eng_chain *c);
int eng_chain_nnodes(const eng_chain *c);

/* Node i at position x (m from the top). */
int eng_chain_set_position(eng_chain *c, int node, double x);
double eng_chain_position(const eng_chain *c, int node);

/* Element between node i and i+1: the chain copies `size` bytes of data (it owns the copy). */
int eng_chain_set_element(eng_chain *c, int i, eng_element_dsm_fn dsm, eng_element_shape_fn shape,
			  const void *data, size_t size);

/* Writes into left and right (each as large as data) the data of the two pieces [0, t L]
 * and [t L, L] of the element, 0 < t < 1: the same element type, shorter. */
typedef int (*eng_element_split_fn)(const void *data, double t, void *left, void *right);

/* Lets the core split element i (after eng_chain_set_element) wherever omega sits within
 * about 1e-6 of one of its clamped-clamped frequencies (its J0 poles): the sweep then
 * condenses its two pieces (at the golden section, whose poles never coincide with the
 * whole element's) through a virtual interior node, so no pivot holds the pole and no
 * Schur complement cancels it; and eng_chain_mode reports such an element (ENG_ESING,
 * eng_chain_pole_element) so that eng_chain_mode_rebuild splits it for the mode.
 * Mathematically the count and the restrained matrix are unchanged (exact condensation).
 * Errors: ENG_EINVAL, ENG_ENOMEM, the split function's. */
int eng_chain_set_element_split(eng_chain *c, int i, eng_element_split_fn split);

/* The dynamic stiffness of element i (between node i and i+1) at omega, as its dsm function
 * gives it (D: (2nd) x (2nd) column-major; dD may be NULL). For recovering internal forces
 * from end displacements. Thread-safe (reads only). */
int eng_chain_element_dsm(const eng_chain *c, int i, double omega, unsigned flags, eng_cplx *D,
			  eng_cplx *dD);

/* Adds a nodal term at node (copies data). Any number per node. */
int eng_chain_add_nodal(eng_chain *c, int node, eng_nodal_fn fn, const void *data, size_t size);

/* Fixes the dofs of node whose bits are set in mask (bit k: dof k). */
int eng_chain_fix(eng_chain *c, int node, unsigned mask);

/* Marks node as a master (kept in the restrained matrix). */
int eng_chain_set_master(eng_chain *c, int node);

/* Number of free master dofs: the order of the restrained matrix. */
int eng_chain_order(const eng_chain *c);
/* For free master dof k of the restrained matrix: its node and dof index. */
int eng_chain_master_dof(const eng_chain *c, int k, int *node, int *dof);

/* The restrained dynamic stiffness matrix at the masters (eq. 2.20, 3.8, 3.14, 3.9).
 * Dg: order x order column-major (order from eng_chain_order), written.
 * count: when non-NULL (requires an undamped, Hermitian chain: flags & ENG_UNDAMPED), the
 *        Wittrick-Williams count J(omega) = sum of element J0 + negative pivots of the
 *        condensation + negative eigenvalues of Dg: the number of natural frequencies of
 *        the whole chain strictly below omega.
 * Returns ENG_ESING when omega is exactly a pole (retry at a nearby omega).
 * Not thread-safe on one chain (it uses the chain's workspace); distinct chains are. */
int eng_chain_restrained(eng_chain *c, double omega, unsigned flags, eng_cplx *Dg, int *count);

/* Wittrick-Williams count alone (undamped): natural frequencies strictly below omega.
 * Perturbs omega by a relative 1e-14 when it lands on a pole. */
int eng_chain_count(eng_chain *c, double omega, int *count);

/* Natural frequencies (undamped) in rad/s, ascending: all those below omega_max, at most
 * nmax of them (omega_max <= 0: the first nmax). Each root is bracketed by the count, then
 * refined to relative tolerance rtol (1e-10 when <= 0) by a safeguarded secant on the
 * eigenvalue of Dg that crosses zero, or by bisection of the count where that eigenvalue is
 * not available (a mode with no motion at the masters).
 * roots: caller array of nmax; *nroots written; *count_below: J(omega_max) when omega_max > 0
 * (may exceed nmax), else J at the last root bracket.
 * Errors: ENG_EMAXITER, ENG_ECANCEL, ENG_ETIME, ENG_ERANGE (no nmax roots below 1e9 rad/s). */
int eng_chain_roots(eng_chain *c, double omega_max, int nmax, double rtol, const eng_control *ctl,
		    double *roots, int *nroots, int *count_below);

/* The mode at natural frequency omega: nodal displacements u (nnodes*nd, node-major, fixed
 * dofs 0) from the null vector of the full nodal dynamic stiffness (inverse iteration on
 * its banded LU), normalised so that the largest |u| over dof `dof_norm` is 1 and real
 * positive where it peaks. modal_mass: eq. 2.14a, u^H (-dD/d(omega^2)) u over all elements
 * and nodal terms (may be NULL).
 * Returns ENG_ESING when an element sits at its own clamped-clamped frequency: the builder
 * should then split that section (eng_chain_pole_element says which). */
int eng_chain_mode(eng_chain *c, double omega, int dof_norm, eng_cplx *u, double *modal_mass);

/* After ENG_ESING from eng_chain_mode: the element index at a pole, or -1. */
int eng_chain_pole_element(const eng_chain *c);

/* Builds a field's chain with extra nodes at extra[0..nextra) (m from the top). */
typedef int (*eng_chain_builder)(void *ctx, const double *extra, int nextra, eng_chain **out);

/* The mode at omega on a chain from build: eng_chain_mode, and while an element sits on its
 * own clamped-clamped frequency (ENG_ESING), the chain is rebuilt with that element split at
 * its golden section (which cannot be a pole as well), at most max_splits times.
 * extra: the caller's extra nodes (nextra of them; the array needs max_splits more slots).
 * On success *chain (caller frees) and *u (its nnodes*nd displacements, caller frees). */
int eng_chain_mode_rebuild(eng_chain_builder build, void *ctx, double *extra, int nextra, int max_splits,
			   double omega, int dof_norm, eng_chain **chain, eng_cplx **u, double *modal_mass);

/* The largest |value| of field dof over the whole exact shape from nodal displacements u
 * at omega: the nodes and, inside every element with a shape function, a scan of
 * 8 (J0 + 1) points (J0: the element's clamped-clamped count, about its number of half
 * waves) refined by golden-section search around the best point (relative 1e-9 in x).
 * *x_peak, *value: its position and complex value. A shape that is zero at every sample
 * point of a caller (all on nodes of the mode) still has its true peak here.
 * Errors: ENG_EINVAL (dof out of range, the shape is zero everywhere), shape errors. */
int eng_chain_shape_peak(const eng_chain *c, double omega, unsigned flags, const eng_cplx *u, int dof,
			 double *x_peak, eng_cplx *value);

/* Field value (dof) at position x (m from the top) from nodal displacements u at omega,
 * through the element's exact shape function. Nodes at x take precedence. */
int eng_chain_shape_at(const eng_chain *c, double omega, unsigned flags, const eng_cplx *u,
		       double x, int dof, eng_cplx *value);

/* Full nodal response to nodal loads: solves D(omega) u = f over all free dofs
 * (f and u: nnodes*nd, node-major). Damped unless flags has ENG_UNDAMPED. */
int eng_chain_solve(eng_chain *c, double omega, unsigned flags, const eng_cplx *f, eng_cplx *u);

#endif
