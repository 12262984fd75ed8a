/* engine/lat_whirl.c: whirl orbits of chosen BHA points (sec. 4.2.8, eq. 4.17, Fig. 4.13-
 * 4.14) under a prescribed elliptical bit orbit plus the bit unbalance, by the forward and
 * backward complex-coordinate chains (lateral.h). */
#include "lateral.h"
#include "limits.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>


void eng_orbit_result_free(eng_orbit_result *r)
{
	if (!r)
		return;
	for (int i = 0; i < r->norbits; i++) {
		free(r->orbits[i].x_m);
		free(r->orbits[i].y_m);
	}
	free(r->orbits);
	free(r->time_s);
	free(r);
}

/* Response amplitudes Z[k] at at[k] of one whirl component at signed frequency om_s:
 * bit force `force` (prescribed == 0), or bit displacement `disp` (prescribed == 1). */
static int component(const eng_model *m, const eng_orbit_params *p, double om_s, int prescribed, eng_cplx amp,
		     const double *at, int nat, eng_cplx *Z)
{
	int st = ENG_OK;
	eng_chain *ch = NULL;
	eng_cplx *f = NULL, *u = NULL;
	eng_model mm = *m;
	if (!prescribed)
		mm.bit.lateral.kind = ENG_LAT_FREE; /* the unbalance response of a free bit */
	eng_lateral_opts o = {.param = ENG_BEAM_FREQUENCY,
			      .spin = p->rpm * 2 * M_PI / 60,
			      .whirl = om_s < 0 ? -1 : 1,
			      .wob = p->wob,
			      .axial_load = p->axial_load};
	if ((st = eng_lateral_chain_alloc(&mm, &o, at, nat, NULL, 0, &ch, NULL)))
		goto out;
	int nn = eng_chain_nnodes(ch), bit = nn - 1;
	f = calloc((size_t)nn * 2, sizeof *f);
	u = calloc((size_t)nn * 2, sizeof *u);
	if (!f || !u) {
		st = ENG_ENOMEM;
		goto out;
	}
	f[2 * bit] = prescribed ? 1.0 : amp;
	if ((st = eng_chain_solve(ch, fabs(om_s), p->flags, f, u)))
		goto out;
	eng_cplx scale = 1.0;
	if (prescribed) {
		if (!(cabs(u[2 * bit]) > 0)) {
			st = ENG_ESING;
			goto out;
		}
		scale = amp / u[2 * bit];
	}
	for (int k = 0; k < nat; k++) {
		eng_cplx v;
		if ((st = eng_chain_shape_at(ch, fabs(om_s), p->flags, u, at[k], 0, &v)))
			goto out;
		Z[k] = v * scale;
	}
out:
	eng_chain_free(ch);
	free(f);
	free(u);
	return st;
}

int eng_whirl_orbits(const eng_model *m, const eng_orbit_params *p, const double *at, int nat,
		     const eng_control *ctl, eng_orbit_result **out)
{
	int st = ENG_OK;
	eng_orbit_result *r = NULL;
	eng_cplx *Za = NULL, *Zb = NULL, *Zu = NULL;
	*out = NULL;
	if (!p || !at || nat < 1 || nat > ENG_ORBIT_MAX_POINTS || p->nsamples < 2 ||
	    p->nsamples > ENG_ORBIT_MAX_SAMPLES || !(p->duration > 0) || !isfinite(p->duration) ||
	    !isfinite(p->rpm) || !isfinite(p->whirl_hz) || !isfinite(p->xc) || !isfinite(p->xs) ||
	    !isfinite(p->yc) || !isfinite(p->ys) || !isfinite(p->unbalance) || !isfinite(p->wob))
		return ENG_EINVAL;
	if ((st = eng_model_check(m)))
		return st;
	double L = eng_model_length(m);
	for (int k = 0; k < nat; k++)
		if (!(at[k] >= 0 && at[k] <= L * (1 + 1e-12)))
			return ENG_EINVAL;
	double Om = 2 * M_PI * p->whirl_hz, spin = p->rpm * 2 * M_PI / 60;
	/* eq. 4.17 in complex form: z_bit = a e^{i Om t} + b e^{-i Om t} */
	eng_cplx a = 0.5 * ((p->xc + p->ys) + I * (p->yc - p->xs));
	eng_cplx b = 0.5 * ((p->xc - p->ys) + I * (p->yc + p->xs));
	if ((cabs(a) > 0 || cabs(b) > 0) && Om == 0)
		return ENG_EINVAL; /* a static bit offset is not a whirl */
	if (m->bit.lateral.kind == ENG_LAT_PINNED || m->bit.lateral.kind == ENG_LAT_CLAMPED)
		if (cabs(a) > 0 || cabs(b) > 0)
			return ENG_EUNSUPPORTED;
	Za = calloc((size_t)nat, sizeof *Za);
	Zb = calloc((size_t)nat, sizeof *Zb);
	Zu = calloc((size_t)nat, sizeof *Zu);
	r = calloc(1, sizeof *r);
	if (!Za || !Zb || !Zu || !r) {
		st = ENG_ENOMEM;
		goto out;
	}
	if (cabs(a) > 0 && (st = component(m, p, Om, 1, a, at, nat, Za)))
		goto out;
	if ((st = eng_control_check(ctl)))
		goto out;
	if (cabs(b) > 0 && (st = component(m, p, -Om, 1, b, at, nat, Zb)))
		goto out;
	if (p->unbalance != 0 && spin != 0 &&
	    (st = component(m, p, spin, 0, p->unbalance * spin * spin, at, nat, Zu)))
		goto out;
	r->nsamples = p->nsamples;
	r->time_s = malloc(sizeof(double) * (size_t)p->nsamples);
	r->orbits = calloc((size_t)nat, sizeof *r->orbits);
	if (!r->time_s || !r->orbits) {
		st = ENG_ENOMEM;
		goto out;
	}
	for (int i = 0; i < p->nsamples; i++)
		r->time_s[i] = p->duration * i / (p->nsamples - 1);
	for (int k = 0; k < nat; k++) {
		eng_orbit *o = &r->orbits[k];
		r->norbits = k + 1;
		o->at_m = at[k];
		o->x_m = malloc(sizeof(double) * (size_t)p->nsamples);
		o->y_m = malloc(sizeof(double) * (size_t)p->nsamples);
		if (!o->x_m || !o->y_m) {
			st = ENG_ENOMEM;
			goto out;
		}
		for (int i = 0; i < p->nsamples; i++) {
			double t = r->time_s[i];
			eng_cplx z =
			    Za[k] * cexp(I * Om * t) + Zb[k] * cexp(-I * Om * t) + Zu[k] * cexp(I * spin * t);
			o->x_m[i] = creal(z);
			o->y_m[i] = cimag(z);
		}
	}
	*out = r;
	r = NULL;
out:
	eng_orbit_result_free(r);
	free(Za);
	free(Zb);
	free(Zu);
	return st;
}
