/* engine/contact.h: the disk-holewall contact element of thesis sec. 6.3 (contact.c): the
 * force a wall exerts on a rotating disk at a beam node and its consistent tangents. Used by
 * the whirl simulation (whirl_fem.c) and the tests.
 *
 * Frame and dof order are those of fem3d.h (ux uy uz rx ry rz at a node). Pure functions on
 * plain structs: reentrant, no allocation. */
#ifndef ENG_CONTACT_H
#define ENG_CONTACT_H

#include "eng.h"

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

#endif
