/* engine/whirl_kin.c: bit whirl kinematics (sec. 5.2): cutter paths, velocities and
 * accelerations, hole lobes, overlap condition, rolling factor and sliding velocity. */
#include "whirl.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define KIN_INT_TOL 1e-9 /* relative tolerance for "is an integer" tests of speed ratios */

void eng_whirl_cutter_state(const eng_whirl_motion *m, double rc, double thc, double t,
			    double out[6])
{
	double W = m->whirl_speed, w = m->rotation_speed, dR = m->whirl_radius;
	double cW = cos(W * t), sW = sin(W * t);
	double cb = cos(thc + w * t), sb = sin(thc + w * t);
	out[0] = dR * cW + rc * cb; /* eq. 5.1 */
	out[1] = dR * sW + rc * sb;
	out[2] = -dR * W * sW - rc * w * sb; /* eq. 5.21 */
	out[3] = dR * W * cW + rc * w * cb;
	out[4] = -dR * W * W * cW - rc * w * w * cb; /* eq. 5.22 */
	out[5] = -dR * W * W * sW - rc * w * w * sb;
}

double eng_whirl_hole_lobes(double whirl_speed, double rotation_speed)
{
	return fabs(whirl_speed / rotation_speed - 1.0); /* eq. 5.9 */
}

double eng_whirl_overlap_phase(int n, double whirl_speed, double rotation_speed)
{
	if (whirl_speed == 0.0)
		return NAN;
	return 2.0 * M_PI * n * rotation_speed / whirl_speed; /* eq. 5.6b */
}

/* x is within KIN_INT_TOL (relative, at least absolute) of an integer, stored in *k */
static int kin_is_integer(double x, long *k)
{
	double r = nearbyint(x);
	if (!isfinite(x) || fabs(x - r) > KIN_INT_TOL * fmax(1.0, fabs(x)))
		return 0;
	if (k)
		*k = (long)r;
	return 1;
}

int eng_whirl_overlap(double whirl_speed, double rotation_speed, int blades, int *n)
{
	long k = 0;
	if (n)
		*n = 0;
	if (blades < 1 || !(rotation_speed != 0.0))
		return 0;
	/* eq. 5.7: Omega/omega = n Z */
	if (!kin_is_integer(whirl_speed / (rotation_speed * blades), &k) || k == 0)
		return 0;
	if (n)
		*n = (int)k;
	return 1;
}

double eng_whirl_rolling_factor(const eng_whirl_motion *m, double bit_radius)
{
	if (!(bit_radius > 0.0) || !(m->rotation_speed != 0.0))
		return NAN;
	/* eq. 5.14 and 5.16 with R_h/R_b - 1 = Delta R / R_b */
	return -(m->whirl_speed / m->rotation_speed) * m->whirl_radius / bit_radius;
}

double eng_whirl_sliding_velocity(double rotation_speed, double bit_radius, double k)
{
	return rotation_speed * bit_radius * (1.0 - k); /* eq. 5.15, 5.17 */
}

double eng_whirl_no_slip_speed(double rotation_speed, double bit_radius, double whirl_radius)
{
	if (!(whirl_radius > 0.0))
		return NAN;
	return -bit_radius * rotation_speed / whirl_radius; /* eq. 5.12 */
}

static int kin_check(const eng_whirl_kin_params *p)
{
	const eng_whirl_motion *m = &p->motion;
	if (!isfinite(m->rotation_speed) || !(m->rotation_speed > 0.0) ||
	    !isfinite(m->whirl_speed) || !isfinite(m->whirl_radius) || !(m->whirl_radius >= 0.0) ||
	    !isfinite(p->bit_radius) || !(p->bit_radius >= 0.0) || p->blades < 0 ||
	    !isfinite(p->duration) || !(p->duration > 0.0) || p->ncutters < 1 || !p->cutters ||
	    p->npoints < 2)
		return ENG_EINVAL;
	if (p->ncutters > ENG_WHIRL_MAX_CUTTERS || p->npoints > ENG_WHIRL_MAX_POINTS ||
	    (long)p->ncutters * p->npoints > ENG_WHIRL_MAX_PATH_SAMPLES)
		return ENG_ERANGE;
	for (int i = 0; i < p->ncutters; i++)
		if (!isfinite(p->cutters[i].radius) || !(p->cutters[i].radius >= 0.0) ||
		    !isfinite(p->cutters[i].phase))
			return ENG_EINVAL;
	return ENG_OK;
}

void eng_whirl_kin_result_free(eng_whirl_kin_result *r)
{
	if (!r)
		return;
	for (int i = 0; r->paths && i < r->npaths; i++) {
		eng_whirl_path *q = &r->paths[i];
		free(q->x); /* one block holds all eight arrays of a path */
	}
	free(r->paths);
	free(r->time);
	memset(r, 0, sizeof(*r));
}

/* eq. 5.5-5.6: cutter j lags cutter i by alpha in (0, 2 pi) on the same radius; its path
 * is the same when alpha Omega / (2 pi omega) is a nonzero integer n (eq. 5.6b). */
static int kin_follows(const eng_whirl_kin_params *p, int j)
{
	const eng_whirl_cutter *c = p->cutters;
	double ratio = p->motion.whirl_speed / p->motion.rotation_speed;
	for (int i = 0; i < j; i++) {
		if (fabs(c[i].radius - c[j].radius) > 1e-12 * fmax(1.0, c[i].radius))
			continue;
		double alpha = fmod(c[i].phase - c[j].phase, 2.0 * M_PI);
		if (alpha < 0.0)
			alpha += 2.0 * M_PI;
		long n;
		if (alpha > 0.0 && kin_is_integer(alpha * ratio / (2.0 * M_PI), &n) && n != 0)
			return i;
	}
	return -1;
}

int eng_whirl_kinematics(const eng_whirl_kin_params *p, const eng_control *ctl,
			 eng_whirl_kin_result *out)
{
	int result;
	eng_whirl_kin_result r;
	memset(&r, 0, sizeof(r));
	memset(out, 0, sizeof(*out));
	if ((result = kin_check(p)) != ENG_OK)
		goto out;

	const eng_whirl_motion *m = &p->motion;
	int np = p->npoints;
	r.npoints = np;
	r.time = malloc(sizeof(double) * (size_t)np);
	r.paths = calloc((size_t)p->ncutters, sizeof(*r.paths));
	if (!r.time || !r.paths) {
		result = ENG_ENOMEM;
		goto out;
	}
	for (int k = 0; k < np; k++)
		r.time[k] = p->duration * k / (np - 1);
	for (int i = 0; i < p->ncutters; i++) {
		if ((result = eng_control_check(ctl)) != ENG_OK)
			goto out;
		eng_whirl_path *q = &r.paths[i];
		double *blk = malloc(sizeof(double) * 8 * (size_t)np);
		if (!blk) {
			result = ENG_ENOMEM;
			goto out;
		}
		r.npaths = i + 1;
		q->x = blk;
		q->y = blk + np;
		q->vx = blk + 2 * (size_t)np;
		q->vy = blk + 3 * (size_t)np;
		q->speed = blk + 4 * (size_t)np;
		q->ax = blk + 5 * (size_t)np;
		q->ay = blk + 6 * (size_t)np;
		q->accel = blk + 7 * (size_t)np;
		q->cutter_radius = p->cutters[i].radius;
		q->phase = p->cutters[i].phase;
		for (int k = 0; k < np; k++) {
			double s[6];
			eng_whirl_cutter_state(m, q->cutter_radius, q->phase, r.time[k], s);
			q->x[k] = s[0];
			q->y[k] = s[1];
			q->vx[k] = s[2];
			q->vy[k] = s[3];
			q->speed[k] = hypot(s[2], s[3]); /* eq. 5.21 */
			q->ax[k] = s[4];
			q->ay[k] = s[5];
			q->accel[k] = hypot(s[4], s[5]); /* eq. 5.22 */
		}
		/* eq. 5.8: R^2 = dR^2 + rc^2 + 2 dR rc cos(...), between |dR - rc| and dR + rc */
		q->radius_min = fabs(m->whirl_radius - q->cutter_radius);
		q->radius_max = m->whirl_radius + q->cutter_radius;
		q->follows = kin_follows(p, i);
		eng_control_progress(ctl, (double)(i + 1) / p->ncutters);
	}

	r.speed_ratio = m->whirl_speed / m->rotation_speed;
	r.hole_lobes = eng_whirl_hole_lobes(m->whirl_speed, m->rotation_speed);
	r.hole_lobes_integer = kin_is_integer(r.hole_lobes, NULL) || r.hole_lobes == 0.0;
	r.overlap = eng_whirl_overlap(m->whirl_speed, m->rotation_speed, p->blades, &r.overlap_n);
	r.rolling_factor = eng_whirl_rolling_factor(m, p->bit_radius);
	r.sliding_velocity = p->bit_radius > 0.0
				     ? eng_whirl_sliding_velocity(m->rotation_speed, p->bit_radius,
								  r.rolling_factor)
				     : NAN;
	r.no_slip_whirl_speed =
		p->bit_radius > 0.0
			? eng_whirl_no_slip_speed(m->rotation_speed, p->bit_radius, m->whirl_radius)
			: NAN;
	r.bending_frequency = fabs(m->whirl_speed - m->rotation_speed);
	*out = r;
	memset(&r, 0, sizeof(r)); /* ownership moved to *out */
out:
	eng_whirl_kin_result_free(&r);
	return result;
}
