/* engine/bar.h: axial and torsional vibration of the drillstring (chapter 3): the exact
 * bar element (eq. 3.3) with distributed viscous or Squire-Whitehouse damping (eq. 3.4-3.6,
 * DESIGN 3.1), lumped masses and inertias (eq. 3.2, 3.13), spring-dampers (eq. 3.1, 3.12,
 * Appendix A), the chain builder and the modal analysis. */
#ifndef ENG_BAR_H
#define ENG_BAR_H

#include "idsm.h"

/* Builds the axial (field = ENG_FIELD_AXIAL) or torsional chain of a model.
 * Nodes are placed at the top, every section junction, every component position, every
 * position in extra_at (m from the top, may be NULL when nextra = 0) and the bit.
 * The bit is always a master; so are the positions in master_at (sensor points, input and
 * output points of a response). Components: shock subs are series spring-dampers (a zero-
 * length element), masses add mass (axial) or inertia (torsional), sensors and stabilizers
 * only place a node. Top and bit ends follow model->top/bit.
 * *out: a new chain, caller frees with eng_chain_free. *master_node (may be NULL): for each
 * master_at[k], its node index; the bit is node eng_chain_nnodes()-1.
 * Errors: ENG_EINVAL (bad model or positions), ENG_ENOMEM. */
int eng_bar_chain_alloc(const eng_model *m, eng_field field, const double *master_at, int nmasters,
			const double *extra_at, int nextra, eng_chain **out, int *master_node);

/* Distributed damping coefficient (N s/m2 for axial; the torsional value is this times
 * J/A, the same decay rate) of a section at omega, by the model's damping model:
 * viscous: the coefficient; Squire-Whitehouse: eq. 3.4 + 3.5 with the section's radii. */
double eng_bar_damping(const eng_model *m, const eng_section *s, double omega);

typedef struct {
	int modes;             /* how many, >= 1 */
	double max_frequency;  /* Hz; <= 0: the first `modes` natural frequencies */
	int shape_points;      /* points of each mode shape along the string, >= 2 */
	double rtol;           /* relative tolerance of each frequency; <= 0: 1e-10 */
} eng_modal_params;

/* Natural frequencies, mode shapes, modal masses and stiffnesses (undamped) of the axial or
 * torsional string: none missed up to max_frequency (Wittrick-Williams). *out: new result,
 * caller frees with eng_modal_result_free. ctl may be NULL. */
int eng_modal_bar(const eng_model *m, eng_field field, const eng_modal_params *p,
		  const eng_control *ctl, eng_modal_result **out);

#endif
