/* engine/fem3d.h: the finite element BHA model of thesis chapter 6: 3D Timoshenko beam
 * elements with consistent mass, assembled into band matrices (fem3d.c). Used by the whirl
 * simulation of sec. 6.4 (whirl_fem.h) and by the tests; the contact element of sec. 6.3 is in
 * contact.h, the HHT-alpha integrator of sec. 6.2.2 in hht.h, band storage in band.h.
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

#include "band.h"
#include "eng.h"
#include "limits.h" /* ENG_FEM3D_MAX_NODES */

/* The mesh's structure (not limits: the caps are in limits.h). */
#define ENG_FEM3D_DOF		  6   /* degrees of freedom per node */
#define ENG_FEM3D_BAND		  11  /* half bandwidth of the assembled matrices (2 nodes - 1) */
#define ENG_FEM3D_DEFAULT_ELEMENT 1.0 /* m: default largest element length */

/* Degrees of freedom of a node, in their order. */
enum { ENG_FEM3D_UX, ENG_FEM3D_UY, ENG_FEM3D_UZ, ENG_FEM3D_RX, ENG_FEM3D_RY, ENG_FEM3D_RZ };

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

#endif
