/* engine/survey.h: the well survey (measured depth, inclination, optional azimuth, linearly
 * interpolated in measured depth) and the soft-string normal force per metre along the
 * string it implies (gravity only, or Johancsik et al. 1984 with the tension x curvature terms). */
#ifndef ENG_SURVEY_H
#define ENG_SURVEY_H

#include "eng.h"

/* Stations top to bottom. n == 0: a vertical well. md ascending strictly (m); inc in [0, pi]
 * (rad); azi (rad) may be NULL (a planar well). Positions on the string are measured depths
 * (the string's top at md 0); below the last station the last inclination (and azimuth)
 * holds, above the first station the first one. Arrays are borrowed. */
typedef struct {
	int n;
	const double *md, *inc, *azi;
} eng_survey;

typedef enum { ENG_NORMAL_GRAVITY, ENG_NORMAL_SOFT_STRING } eng_normal_model;

/* ENG_OK, or ENG_EINVAL with *bad (may be NULL) the index of the first station that is not
 * finite, not strictly below the one before, or whose inclination is outside [0, pi]. */
int eng_survey_check(const eng_survey *s, int *bad);

/* Inclination (rad) at measured depth md, and the md-derivatives of inclination and of
 * azimuth (rad/m: constant between stations, 0 outside them). s may be NULL (vertical). */
void eng_survey_at(const eng_survey *s, double md, double *inc, double *dinc, double *dazi);

/* Buoyed weight per metre of a section (N/m): g A (rho_steel - rho_mud), the mud inside and
 * outside the pipe (Archimedes on the steel area); no mud: g A rho_steel. */
double eng_survey_buoyed_weight(const eng_model *m, const eng_section *sec);

/* The effective tension T(s) (N, positive in tension) and the normal force per metre N(s)
 * (N/m) at the n ascending positions at[] (m from the top, within [0, L]):
 *   dT/ds = -w cos(inc), T(L) = bit_tension (0 off bottom, -WOB on bottom),
 * integrated exactly (inc is linear in md between stations, w constant per section);
 * the axial drag of a rotating string is neglected (the friction acts tangentially).
 * gravity:     N = w sin(inc);
 * soft_string: N = sqrt((T sin(inc) dazi/ds)^2 + (T dinc/ds - w sin(inc))^2).
 * Sign: the equilibrium of a string element, d(T t)/ds + w e_z + N = 0, gives the in-plane
 * normal component w sin(inc) - T dinc/ds (tension in a build pulls the string to the high
 * side); Johancsik's printed "+" is the same law with the dogleg counted positive in a drop.
 * T or N may be NULL. Errors: ENG_EINVAL (bad model, survey or positions). */
int eng_survey_normal_force(const eng_model *m, const eng_survey *s, eng_normal_model model,
			    double bit_tension, int n, const double *at, double *T, double *N);

#endif
