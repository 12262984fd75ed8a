/* engine/whirl_regime.c: the whirl-regime rule and the steady-state window of a simulated orbit
 * (whirl_regime.h), shared by the lumped and FE whirl simulations. */
#include "whirl_regime.h"

#include <math.h>
#include <string.h>

#include "whirl.h"

const char *eng_whirl_regime_name(eng_whirl_regime r)
{
	switch (r) {
	case ENG_WHIRL_FORWARD_SYNCHRONOUS:
		return "forward_synchronous";
	case ENG_WHIRL_FORWARD:
		return "forward";
	case ENG_WHIRL_BACKWARD:
		return "backward";
	case ENG_WHIRL_NONE:
	default:
		return "none";
	}
}

eng_whirl_regime eng_whirl_regime_classify(const eng_whirl_regime_rule *rule, int qualifies, double omega,
					   double whirl_speed, double whirl_radius)
{
	eng_whirl_regime regime = ENG_WHIRL_NONE;
	if (!qualifies || !(whirl_radius >= rule->min_radius))
		goto out;
	if (fabs(whirl_speed - omega) <= rule->sync_tolerance * omega)
		regime = ENG_WHIRL_FORWARD_SYNCHRONOUS;
	else if (fabs(whirl_speed) <= rule->still_tolerance * omega)
		regime = ENG_WHIRL_NONE;
	else
		regime = whirl_speed > 0.0 ? ENG_WHIRL_FORWARD : ENG_WHIRL_BACKWARD;
out:
	return regime;
}

void eng_whirl_window_init(eng_whirl_window *w, double t_start, double t_end, double clearance)
{
	memset(w, 0, sizeof(*w));
	w->t_start = t_start;
	w->t_mid = 0.5 * (t_start + t_end);
	w->clearance = clearance;
}

/* Widens the half's radius range to [lo, hi]. */
static void range(eng_whirl_half *h, double lo, double hi)
{
	if (h->weight == 0.0 || lo < h->rmin)
		h->rmin = lo;
	if (h->weight == 0.0 || hi > h->rmax)
		h->rmax = hi;
}

void eng_whirl_window_add(eng_whirl_window *w, double t, double X, double Y, double Xd, double Yd)
{
	if (t < w->t_start)
		return;
	eng_whirl_half *h = &w->h[t < w->t_mid ? 0 : 1];
	double r2 = X * X + Y * Y, r = sqrt(r2);
	/* eq. 5.42: Omega = (X Y' - Y X') / (X^2 + Y^2); undefined at the centre */
	double W = r2 > 0.0 ? (X * Yd - Y * Xd) / r2 : 0.0;
	range(h, r, r);
	h->weight += 1.0;
	h->speed += W;
	h->radius += r;
	h->contact += r > w->clearance;
}

void eng_whirl_window_add_step(eng_whirl_window *w, double t0, double X0, double Y0, double t1, double X1,
			       double Y1)
{
	double tm = 0.5 * (t0 + t1);
	if (tm < w->t_start)
		return;
	eng_whirl_half *h = &w->h[tm < w->t_mid ? 0 : 1];
	double r0 = hypot(X0, Y0), r1 = hypot(X1, Y1), dt = t1 - t0;
	range(h, fmin(r0, r1), fmax(r0, r1));
	h->weight += dt;
	/* eq. 5.42 integrated exactly over the step: the angle swept */
	h->speed += atan2(X0 * Y1 - Y0 * X1, X0 * X1 + Y0 * Y1);
	h->radius += 0.5 * (r0 + r1) * dt;
	if (r1 > w->clearance)
		h->contact += dt;
}

void eng_whirl_window_classify(const eng_whirl_window *w, double rotation_speed, double min_radius,
			       struct eng_whirl_simulation *s)
{
	const eng_whirl_half *a = &w->h[0], *b = &w->h[1];
	double om = rotation_speed, T = a->weight + b->weight;
	s->regime = ENG_WHIRL_NONE;
	s->steady = 0;
	s->window_start = w->t_start;
	if (!(a->weight > 0) || !(b->weight > 0))
		return;
	s->whirl_speed = (a->speed + b->speed) / T;
	s->whirl_radius = (a->radius + b->radius) / T;
	s->radius_min = fmin(a->rmin, b->rmin);
	s->radius_max = fmax(a->rmax, b->rmax);
	s->contact_fraction = (a->contact + b->contact) / T;
	s->contact = a->contact + b->contact > 0;
	double Wa = a->speed / a->weight, Wb = b->speed / b->weight;
	double ra = a->radius / a->weight, rb = b->radius / b->weight;
	s->steady = fabs(Wa - Wb) <= ENG_WHIRL_STEADY_TOL * fmax(fabs(s->whirl_speed), om) &&
		    fabs(ra - rb) <= ENG_WHIRL_STEADY_TOL * s->whirl_radius;
	eng_whirl_regime_rule rule = {min_radius, ENG_WHIRL_SYNC_TOL, ENG_WHIRL_STILL_TOL};
	s->regime = eng_whirl_regime_classify(&rule, s->steady, om, s->whirl_speed, s->whirl_radius);
}
