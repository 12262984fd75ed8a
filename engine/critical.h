/* engine/critical.h: critical rotation speeds of the BHA (sec. 4.2.7, Fig. 4.9): the rpm at
 * which an excitation of order n (n x the rotation) meets a whirl natural frequency. */
#ifndef ENG_CRITICAL_H
#define ENG_CRITICAL_H

#include "lateral.h"

/* One crossing of the excitation line f = order * rpm / 60 with a whirl frequency. */
typedef struct {
	double rpm;	     /* critical rotation speed, rev/min */
	double frequency_hz; /* order * rpm / 60: the whirl frequency met there */
	int order;	     /* the excitation order */
	int whirl;	     /* +1 forward, -1 backward */
	int mode;	     /* rank of that frequency among its direction's at that rpm (1: lowest) */
} eng_critical_speed;

typedef struct {
	double rpm_from, rpm_to; /* rev/min, 0 <= from < to */
	int samples;		 /* >= 2: counts taken at equally spaced rpm, bisected between */
	double wob;		 /* N, compression at the bit */
	eng_axial_load axial_load;
	const int *orders; /* norders excitation orders, each >= 1 */
	int norders;
	double rtol; /* relative tolerance on the critical rpm (<= 0: 1e-9) */
} eng_critical_params;

/* Every critical speed in [rpm_from, rpm_to] of every order, both whirl directions. The
 * condition is exact through the Wittrick-Williams count: at spin N (rpm), the count J_d(N)
 * of whirl frequencies of direction d strictly below order * N / 60 (the chain of that
 * direction built at that spin, lateral.h: D is real symmetric per direction and the count is
 * the number of its frequencies below the trial frequency) changes by one at each crossing;
 * J_d is sampled at `samples` rpm and every change is bisected to rtol. A mode that crosses
 * the line and back within one sample step is not seen (its count does not change between
 * samples): a finer `samples` resolves it. The model must not be buckled under the WOB
 * (eng_modal_lateral's check: *buckled = 1 and no crossing then, ENG_OK).
 * *out: new array of *n crossings ascending in rpm (caller frees with free; NULL when none).
 * Errors: ENG_EINVAL, ENG_ENOMEM, ENG_ERANGE (more than ENG_CRITICAL_MAX_SPEEDS crossings),
 * ENG_ECANCEL, ENG_ETIME, core errors. Thread-safe (no shared state). */
int eng_critical_speeds(const eng_model *m, const eng_critical_params *p, const eng_control *ctl,
			eng_critical_speed **out, int *n, int *buckled);

#endif
