/* tests/engine/test_stickslip.c: the torsional stick-slip engine (stickslip.h, survey.h) against
 * the modal analysis of bar.h, closed forms of the static analytics and of the damper-ended
 * string's stability, its own convergence, and the published behaviour of Aarsnes & Shor 2018. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bar.h"
#include "check.h"
#include "stickslip.h"

static const eng_material steel = {210e9, 81e9, 7850, 0.3, 0.5};
#define IN  0.0254
#define DEG (M_PI / 180)

static eng_section sec(double L, double od, double id)
{
	eng_section s = {.length = L, .outer_diameter = od, .inner_diameter = id, .material = steel};
	return s;
}

static double polar(const eng_section *s)
{
	return M_PI / 32 * (pow(s->outer_diameter, 4) - pow(s->inner_diameter, 4));
}

static double area(const eng_section *s)
{
	return M_PI / 4 * (pow(s->outer_diameter, 2) - pow(s->inner_diameter, 2));
}

static eng_stickslip_params base_params(void)
{
	eng_stickslip_params p = {0};
	p.normal_force = ENG_NORMAL_SOFT_STRING;
	p.top_drive.type = ENG_SS_TD_STIFF;
	p.top_drive.speed = 1;
	p.bit.law = ENG_SS_BIT_OFF_BOTTOM;
	p.duration = 10;
	p.output_interval = 0.01;
	p.tolerance = 1e-3;
	p.scheme = ENG_SS_CHARACTERISTICS;
	return p;
}

/* the frequency (Hz) near f0 maximising the Hann-windowed DFT magnitude of y - mean */
static double peak_freq(const double *t, const double *y, int i0, int n, double f0)
{
	double mean = 0;
	for (int i = i0; i < n; i++)
		mean += y[i];
	mean /= n - i0;
	double best = f0, bm = -1;
	double lo = 0.9 * f0, hi = 1.1 * f0;
	for (int pass = 0; pass < 4; pass++) {
		double step = (hi - lo) / 200;
		for (int j = 0; j <= 200; j++) {
			double f = lo + j * step, re = 0, im = 0;
			for (int i = i0; i < n; i++) {
				double w = 0.5 - 0.5 * cos(2 * M_PI * (i - i0) / (n - 1 - i0));
				re += w * (y[i] - mean) * cos(2 * M_PI * f * t[i]);
				im -= w * (y[i] - mean) * sin(2 * M_PI * f * t[i]);
			}
			double mag = re * re + im * im;
			if (mag > bm) {
				bm = mag;
				best = f;
			}
		}
		lo = best - 2 * step;
		hi = best + 2 * step;
	}
	return best;
}

/* friction off: a small step of the (stiff) top speed rings at the modal.torsional frequencies */
static void test_ring(void)
{
	eng_section s[2] = {sec(1500, 5 * IN, 4.276 * IN), sec(180, 6.75 * IN, 2.8125 * IN)};
	eng_model m = {.nsections = 2, .sections = s};
	m.top.torsional.fixed = 1;
	m.bit.inertia = 30;
	eng_modal_params mp = {.modes = 3, .shape_points = 11, .rtol = 1e-12};
	eng_modal_result *mr = NULL;
	int st = eng_modal_bar(&m, ENG_FIELD_TORSIONAL, &mp, NULL, &mr);
	CHECK(st == ENG_OK && mr && mr->nmodes == 3, "ring: modal analysis (%s)", eng_strerror(st));
	if (st)
		return;
	eng_stickslip_params p = base_params();
	p.mu_static = p.mu_dynamic = 0;
	p.top_drive.speed = 0.1;
	p.duration = 40;
	p.output_interval = 0.004;
	p.tolerance = 2e-3; /* travel times within 0.2 %: the frequencies to well within 0.5 % */
	eng_stickslip_result *r = NULL;
	st = eng_stickslip_run_alloc(&m, &p, NULL, &r);
	CHECK(st == ENG_OK && r, "ring: run (%s)", eng_strerror(st));
	if (!st) {
		for (int k = 0; k < 3; k++) {
			double f =
			    peak_freq(r->time, r->bit_speed, 0, r->nsamples, mr->modes[k].frequency_hz);
			char name[64];
			snprintf(name, sizeof name, "ring: bit speed peak at torsional mode %d (Hz)", k + 1);
			CHECK_REL(f, mr->modes[k].frequency_hz, 5e-3, name);
		}
		printf("# ring: %ld cells, dt %.3g s, travel-time error %.2e\n", r->cells, r->dt,
		       r->travel_time_error);
	}
	eng_stickslip_result_free(r);
	eng_modal_result_free(mr);
}

/* A uniform vertical string, the top drive a pure damper kp (no inertia, no integral) and a
 * massless Stribeck bit: each end reflects a torsional wave by (c_end - Z)/(c_end + Z), so every
 * mode grows at (c / 2L) ln |r_top r_bit| (c_b = dT/domega < 0 at the bit), and the string is
 * neutral where |r_top r_bit| = 1: for kp > Z at |c_b| = Z^2 / kp, i.e. at the bit speed
 *   Omega_c = v ln(W a (mu_s - mu_d) kp / (v Z^2)). */
#define SB_L 1000.0
static void stribeck_setup(eng_section *s, eng_model *m, eng_stickslip_params *p, double *Z, double *wc)
{
	*s = sec(SB_L, 5 * IN, 4.276 * IN);
	memset(m, 0, sizeof *m);
	m->nsections = 1;
	m->sections = s;
	*p = base_params();
	*Z = polar(s) * sqrt(steel.shear_modulus * steel.density);
	p->top_drive.type = ENG_SS_TD_PI;
	p->top_drive.kp = 3 * *Z;
	p->top_drive.ki = 0;
	p->top_drive.inertia = 0;
	p->bit.law = ENG_SS_BIT_STRIBECK;
	p->bit.radius = 0.108;
	p->bit.mu_static = 0.8;
	p->bit.mu_dynamic = 0.5;
	p->bit.decay_speed = 4;
	p->bit.wob = 28830;
	double v = p->bit.decay_speed, kp = p->top_drive.kp;
	*wc =
	    v * log(p->bit.wob * p->bit.radius * (p->bit.mu_static - p->bit.mu_dynamic) * kp / (v * *Z * *Z));
}

static double stribeck_torque(const eng_ss_bit *b, double w)
{
	return b->wob * b->radius *
	       (b->mu_dynamic + (b->mu_static - b->mu_dynamic) * exp(-w / b->decay_speed));
}

static void test_stribeck_stability(void)
{
	eng_section s;
	eng_model m;
	eng_stickslip_params p;
	double Z, wc, c = sqrt(steel.shear_modulus / steel.density);
	stribeck_setup(&s, &m, &p, &Z, &wc);
	printf("# stribeck: Z %.4g N m s, closed-form critical bit speed %.6g rad/s\n", Z, wc);
	for (int side = 0; side < 2; side++) {
		double w = side ? 1.25 * wc : 0.8 * wc;
		p.top_drive.speed = w; /* the linearisation point: the bit's steady speed */
		eng_ss_stability *st = NULL;
		int rc = eng_stickslip_stability_alloc(&m, &p, 3, side ? 3 * wc : 0, NULL, &st);
		CHECK(rc == ENG_OK && st, "stability at %.3g rad/s (%s)", w, eng_strerror(rc));
		if (rc)
			continue;
		double kp = p.top_drive.kp,
		       cb = -(p.bit.wob * p.bit.radius * (p.bit.mu_static - p.bit.mu_dynamic) /
			      p.bit.decay_speed * exp(-w / p.bit.decay_speed));
		double rt = (kp - Z) / (kp + Z), rb = (cb - Z) / (cb + Z),
		       g = c / (2 * SB_L) * log(fabs(rt * rb));
		CHECK_REL(st->bit_slope, cb, 1e-12, "stability: Stribeck slope at the bit");
		for (int k = 0; k < 3; k++) {
			double wd = c / (2 * SB_L) * (M_PI + 2 * M_PI * k); /* r < 0: arg pi */
			CHECK_ABS(creal(st->s[k]), g, 1e-7 * fabs(g) + 1e-9,
				  "stability: growth rate of mode (closed form)");
			CHECK_REL(cimag(st->s[k]), wd, 1e-8,
				  "stability: damped frequency of mode (closed form)");
		}
		if (side)
			CHECK_REL(st->critical_speed, wc, 1e-6,
				  "stability: critical bit speed (closed form)");
		eng_ss_stability_free(st);
		/* the time simulation at that operating point: the setpoint that runs the bit at w */
		eng_stickslip_params q = p;
		q.top_drive.speed = w + stribeck_torque(&p.bit, w) / kp;
		q.top_drive.ramp = 0.5;
		q.duration = 40;
		q.tolerance = 4e-3; /* one uniform section: the transport is exact at any cell size */
		eng_stickslip_result *r = NULL;
		rc = eng_stickslip_run_alloc(&m, &q, NULL, &r);
		CHECK(rc == ENG_OK, "stribeck run (%s)", eng_strerror(rc));
		if (rc)
			continue;
		printf("# stribeck %s critical: regime %d severity %.3g stuck %.3g mean %.4g max %.4g period "
		       "%.4g\n",
		       side ? "above" : "below", r->summary.regime, r->summary.severity,
		       r->summary.stuck_fraction, r->summary.bit_speed_mean, r->summary.bit_speed_max,
		       r->summary.period);
		if (side)
			CHECK(r->summary.regime == ENG_SS_SMOOTH &&
				  fabs(r->summary.bit_speed_mean - w) < 1e-3 * w,
			      "stribeck above the critical speed: smooth at the operating point (mean %.6g "
			      "want %.6g)",
			      r->summary.bit_speed_mean, w);
		else
			CHECK(r->summary.regime == ENG_SS_STICK_SLIP,
			      "stribeck below the critical speed: stick-slip");
		eng_stickslip_result_free(r);
	}
}

/* static analytics against closed forms */
static void test_statics(void)
{
	eng_ss_summary o;
	int st;
	/* (a) gravity, a straight hole at 60 deg, two sections, viscous damping, a Stribeck bit:
	 * N = w sin i, T_s = sum mu_s w_i sin i r_i L_i, twist = int T_f / GJ, rotating =
	 * mu_d sum w_i sin i r_i L_i + Omega sum c_t,i L_i + W a mu(Omega) */
	{
		eng_section s[2] = {sec(2000, 5 * IN, 4.276 * IN), sec(250, 6.5 * IN, 2.8125 * IN)};
		eng_model m = {.nsections = 2, .sections = s};
		m.mud.present = 1;
		m.mud.density = 1300;
		m.damping.model = ENG_DAMP_VISCOUS;
		m.damping.coefficient = 20;
		double md[2] = {0, 2250}, inc[2] = {60 * DEG, 60 * DEG};
		eng_survey sv = {2, md, inc, NULL};
		eng_stickslip_params p = base_params();
		p.survey = &sv;
		p.normal_force = ENG_NORMAL_GRAVITY;
		p.mu_static = 0.3;
		p.mu_dynamic = 0.2;
		p.top_drive.speed = 12;
		p.bit.law = ENG_SS_BIT_STRIBECK;
		p.bit.wob = 1e5;
		p.bit.radius = 0.108;
		p.bit.mu_static = 0.7;
		p.bit.mu_dynamic = 0.4;
		p.bit.decay_speed = 5;
		st = eng_stickslip_statics(&m, &p, &o);
		CHECK(st == ENG_OK, "statics (a) (%s)", eng_strerror(st));
		double q[2], GJ[2], ct[2], L1 = 2000, L2 = 250;
		for (int i = 0; i < 2; i++) {
			double w = ENG_STANDARD_GRAVITY * area(&s[i]) * (steel.density - 1300);
			q[i] = w * sin(60 * DEG) * s[i].outer_diameter / 2; /* per unit mu */
			GJ[i] = steel.shear_modulus * polar(&s[i]);
			ct[i] = 20 * polar(&s[i]) / area(&s[i]);
		}
		double Ts = 0.3 * (q[0] * L1 + q[1] * L2);
		double tw =
		    0.3 * ((q[1] * L2 * L1 + q[0] * L1 * L1 / 2) / GJ[0] + q[1] * L2 * L2 / (2 * GJ[1]));
		double rot = 0.2 * (q[0] * L1 + q[1] * L2) + 12 * (ct[0] * L1 + ct[1] * L2) +
			     1e5 * 0.108 * (0.4 + 0.3 * exp(-12.0 / 5));
		CHECK_REL(o.static_friction_torque, Ts, 1e-6,
			  "statics (a): static friction torque (closed form)");
		CHECK_REL(o.twist_at_breakover, tw, 1e-6, "statics (a): twist at breakover (closed form)");
		CHECK_REL(o.rotating_friction_torque, rot, 1e-6,
			  "statics (a): rotating friction torque (closed form)");
	}
	/* (b) soft string in a build from 60 to 90 deg at k rad/m, off bottom: T(s) = w (sin i_L -
	 * sin i(s)) / k, N = w |2 sin i(s) - sin i_L| (tension lifts the string to the high side) */
	{
		double L = 1500, i0 = 60 * DEG, iL = 90 * DEG, k = (iL - i0) / L;
		eng_section s[1] = {sec(L, 5 * IN, 4.276 * IN)};
		eng_model m = {.nsections = 1, .sections = s};
		double md[2] = {0, L}, inc[2] = {i0, iL};
		eng_survey sv = {2, md, inc, NULL};
		eng_stickslip_params p = base_params();
		p.survey = &sv;
		p.mu_static = 0.25;
		p.mu_dynamic = 0.2;
		st = eng_stickslip_statics(&m, &p, &o);
		CHECK(st == ENG_OK, "statics (b) (%s)", eng_strerror(st));
		double w = ENG_STANDARD_GRAVITY * area(&s[0]) * steel.density, r = s[0].outer_diameter / 2;
		double GJ = steel.shear_modulus * polar(&s[0]);
		double Ts = 0.25 * r * w * (2 * (cos(i0) - cos(iL)) / k - sin(iL) * L);
		double tw = 0.25 * r * w / GJ *
			    (2 / k * ((sin(iL) - sin(i0)) / k - L * cos(iL)) - sin(iL) * L * L / 2);
		CHECK_REL(o.static_friction_torque, Ts, 1e-6,
			  "statics (b) soft string: static friction torque (closed form)");
		CHECK_REL(o.twist_at_breakover, tw, 1e-6,
			  "statics (b) soft string: twist at breakover (closed form)");
		CHECK_REL(o.rotating_friction_torque, Ts * 0.2 / 0.25, 1e-6,
			  "statics (b): rotating friction torque");
	}
	/* (c) a horizontal turn at phi' rad/m, weightless string (mud as dense as steel), on bottom:
	 * N = WOB phi', rotating = mu_d WOB phi' r L + the bit torque */
	{
		double L = 800, dphi = 0.5 * DEG / 30;
		eng_section s[1] = {sec(L, 5 * IN, 4.276 * IN)};
		eng_model m = {.nsections = 1, .sections = s};
		m.mud.present = 1;
		m.mud.density = steel.density;
		double md[2] = {0, L}, inc[2] = {90 * DEG, 90 * DEG}, azi[2] = {0, dphi * L};
		eng_survey sv = {2, md, inc, azi};
		eng_stickslip_params p = base_params();
		p.survey = &sv;
		p.mu_static = 0.3;
		p.mu_dynamic = 0.2;
		p.top_drive.speed = 10;
		p.bit.law = ENG_SS_BIT_STRIBECK;
		p.bit.wob = 8e4;
		p.bit.radius = 0.1;
		p.bit.mu_static = 0.6;
		p.bit.mu_dynamic = 0.6;
		p.bit.decay_speed = 1;
		st = eng_stickslip_statics(&m, &p, &o);
		CHECK(st == ENG_OK, "statics (c) (%s)", eng_strerror(st));
		double rot = 0.2 * 8e4 * dphi * s[0].outer_diameter / 2 * L + 8e4 * 0.1 * 0.6;
		CHECK_ABS(o.static_friction_torque, 0, 1e-9,
			  "statics (c): no static friction off bottom without weight");
		CHECK_REL(o.rotating_friction_torque, rot, 1e-6,
			  "statics (c) soft string azimuth term: rotating torque");
	}
}

/* the MOC's convergence in the time step (= the cell size) and as the Karnopp band -> 0 */
static void test_convergence(void)
{
	eng_section s;
	eng_model m;
	eng_stickslip_params p;
	double Z, wc;
	stribeck_setup(&s, &m, &p, &Z, &wc);
	double w = 0.8 * wc;
	p.top_drive.speed = w + stribeck_torque(&p.bit, w) / p.top_drive.kp;
	p.top_drive.ramp = 0.5;
	p.duration = 20;
	double tols[4] = {1.6e-2, 8e-3, 4e-3, 2e-3}, per[4], bmax[4];
	for (int i = 0; i < 4; i++) {
		p.tolerance = tols[i];
		eng_stickslip_result *r = NULL;
		int st = eng_stickslip_run_alloc(&m, &p, NULL, &r);
		per[i] = st ? NAN : r->summary.period;
		bmax[i] = st ? NAN : r->summary.bit_speed_max;
		printf("# convergence: tol %.0e cells %ld period %.6f bit max %.6f\n", tols[i],
		       st ? 0 : r->cells, per[i], bmax[i]);
		eng_stickslip_result_free(r);
	}
	double d1 = fabs(bmax[1] - bmax[0]), d2 = fabs(bmax[2] - bmax[1]), d3 = fabs(bmax[3] - bmax[2]);
	CHECK(d3 < d1 && d3 <= 0.01 * bmax[3],
	      "convergence in dt: bit speed max differences %.2e %.2e %.2e shrink, last < 1 %%", d1, d2, d3);
	CHECK(fabs(per[3] - per[2]) <= 0.01 * per[3], "convergence in dt: period %.6f vs %.6f within 1 %%",
	      per[3], per[2]);
	double bands[4] = {1e-1, 1e-2, 1e-3, 0}, sf[4], bm[4];
	p.tolerance = 4e-3;
	for (int i = 0; i < 4; i++) {
		p.stick_band = bands[i];
		eng_stickslip_result *r = NULL;
		int st = eng_stickslip_run_alloc(&m, &p, NULL, &r);
		sf[i] = st ? NAN : r->summary.stuck_fraction;
		bm[i] = st ? NAN : r->summary.bit_speed_max;
		printf("# regularisation: band %.0e stuck %.6f bit max %.6f\n", bands[i], sf[i], bm[i]);
		eng_stickslip_result_free(r);
	}
	double e0 = fabs(sf[0] - sf[3]), e1 = fabs(sf[1] - sf[3]), e2 = fabs(sf[2] - sf[3]);
	CHECK(e2 < e1 && e1 < e0 && e2 <= 1e-3 && fabs(bm[2] - bm[3]) <= 1e-3 * bm[3],
	      "regularisation: as the Karnopp band -> 0 the stuck fraction converges to the set-valued "
	      "law's (differences %.2e %.2e %.2e)",
	      e0, e1, e2);
}

static void test_bad_input(void)
{
	eng_section s[1] = {sec(1000, 5 * IN, 4.276 * IN)};
	eng_model m = {.nsections = 1, .sections = s};
	const char *f = NULL;
	double md[3] = {0, 500, 400}, inc[3] = {0, 0.1, 0.2};
	eng_survey sv = {3, md, inc, NULL};
	eng_stickslip_params p = base_params();
	p.survey = &sv;
	CHECK(eng_stickslip_check(&m, &p, &f) == ENG_EINVAL && f && !strcmp(f, "well.survey"),
	      "bad: md not increasing");
	md[2] = 600;
	inc[1] = 3.5;
	CHECK(eng_stickslip_check(&m, &p, &f) == ENG_EINVAL && f && !strcmp(f, "well.survey"),
	      "bad: inclination > 180 deg");
	inc[1] = 0.1;
	CHECK(eng_stickslip_check(&m, &p, &f) == ENG_OK && !f, "good survey accepted");
	p.mu_static = -0.1;
	CHECK(eng_stickslip_check(&m, &p, &f) == ENG_EINVAL && f && !strcmp(f, "friction.static"),
	      "bad: negative static friction");
	p.mu_static = 0.2;
	p.mu_dynamic = 0.3;
	CHECK(eng_stickslip_check(&m, &p, &f) == ENG_EINVAL && f && !strcmp(f, "friction.dynamic"),
	      "bad: dynamic above static");
	p.mu_dynamic = 0.1;
	p.top_drive.type = ENG_SS_TD_PI;
	p.top_drive.kp = 0;
	p.top_drive.ki = 100;
	CHECK(eng_stickslip_check(&m, &p, &f) == ENG_EINVAL && f && !strcmp(f, "top_drive.controller"),
	      "bad: PI unstable on the rigid string");
}

/* Aarsnes & Shor 2018 in spirit: off bottom in a deviated well (vertical to 500 m, build to
 * 60 deg at 1100 m, tangent), the bit stops and slips while the surface torque oscillates
 * within [tau_max (1 - 2 (1 - mu_d / mu_s)), the static friction torque]. This is a range check
 * only (issue 17 item open): the cycle found here swings about the rotating torque (about
 * 8..10.8 kN m against a static friction torque of 16 kN m), i.e. the lower string sticks while
 * the upper string slides; the string breaks free progressively under the point-wise stick law,
 * so the surface torque does not climb to the whole string's static friction torque as in the
 * anchor's cycle. */
static void as_setup(eng_section *s, eng_model *m, eng_survey *sv, eng_stickslip_params *p)
{
	static double md[3] = {500, 1100, 2700}, inc[3] = {0, 60 * DEG, 60 * DEG};
	s[0] = sec(2500, 5 * IN, 4.276 * IN);
	s[1] = sec(200, 6.75 * IN, 2.8125 * IN);
	memset(m, 0, sizeof *m);
	m->nsections = 2;
	m->sections = s;
	m->mud.present = 1;
	m->mud.density = 1200;
	m->bit.inertia = 50;
	*sv = (eng_survey){3, md, inc, NULL};
	*p = base_params();
	p->survey = sv;
	p->mu_static = 0.3;
	p->mu_dynamic = 0.195;
	p->top_drive = (eng_ss_top_drive){ENG_SS_TD_PI, 2900, 10 * M_PI / 30, 38000, 100000, 1};
	p->duration = 40;
}

static void test_aarsnes_shor(void)
{
	eng_section s[2];
	eng_model m;
	eng_survey sv;
	eng_stickslip_params p;
	as_setup(s, &m, &sv, &p);
	double per[3], tols[3] = {4e-3, 2e-3, 1e-3};
	for (int i = 0; i < 3; i++) {
		eng_stickslip_result *r = NULL;
		p.tolerance = tols[i];
		p.duration = 25;
		int st = eng_stickslip_run_alloc(&m, &p, NULL, &r);
		CHECK(st == ENG_OK, "aarsnes-shor run at tolerance %.0e (%s)", tols[i], eng_strerror(st));
		if (st)
			return;
		const eng_ss_summary *o = &r->summary;
		double tmin = o->surface_torque_max * (1 - 2 * (1 - p.mu_dynamic / p.mu_static));
		per[i] = o->period;
		printf("# aarsnes-shor tol %.0e: regime %d severity %.3f stuck %.3f period %.4f s; surface "
		       "torque "
		       "%.0f..%.0f N m, static %.0f, AS minimum %.0f, rotating %.0f\n",
		       tols[i], o->regime, o->severity, o->stuck_fraction, o->period, o->surface_torque_min,
		       o->surface_torque_max, o->static_friction_torque, tmin, o->rotating_friction_torque);
		if (i == 1) {
			CHECK(o->regime != ENG_SS_SMOOTH && o->severity > 0.5,
			      "aarsnes-shor: the lower string stops and slips (severity %.3f)", o->severity);
			CHECK(o->surface_torque_max <= o->static_friction_torque &&
				  o->surface_torque_min >= tmin &&
				  o->surface_torque_min < o->rotating_friction_torque &&
				  o->surface_torque_max > o->rotating_friction_torque,
			      "aarsnes-shor: the surface torque oscillates about the rotating torque within "
			      "[tau_max (1 - 2 (1 - mu_d/mu_s)), static friction torque]");
		}
		eng_stickslip_result_free(r);
	}
	/* observed: about first order (stick and slip events fall on the dt grid), so the halving
	 * differences shrink and the last is within 1.5 % */
	CHECK(fabs(per[2] - per[1]) < fabs(per[1] - per[0]) && fabs(per[2] - per[1]) <= 1.5e-2 * per[2],
	      "convergence in dt (deviated well): stick-slip period %.4f %.4f %.4f s", per[0], per[1],
	      per[2]);
}

/* The uncoupled RGD bit (imposed rate of penetration V): its s -> 0 slope -pi eps a^2 V / Omega^2
 * (closed form of d/dOmega of eps a^2 (2 pi V / Omega) / 2), the critical speed of the delayed
 * law on the damper-topped string, and the time simulation on both sides of it. */
static void test_detournay(void)
{
	eng_section s;
	eng_model m;
	eng_stickslip_params p;
	double Z, wc;
	stribeck_setup(&s, &m, &p, &Z, &wc);
	eng_ss_bit *b = &p.bit;
	b->law = ENG_SS_BIT_DETOURNAY;
	b->radius = 0.108;
	b->epsilon = 5e7;
	b->zeta = 0.6;
	b->sigma = 6e7;
	b->contact_length = 1.2e-3;
	b->mu = 0.6;
	b->gamma = 1;
	b->blades = 4;
	b->rop = 20.0 / 3600;
	b->wob = 5e4;
	p.top_drive.speed = 10;
	eng_ss_stability *st = NULL;
	int rc = eng_stickslip_stability_alloc(&m, &p, 3, 40, NULL, &st);
	CHECK(rc == ENG_OK && st, "rgd: stability (%s)", eng_strerror(rc));
	if (rc)
		return;
	CHECK_REL(st->bit_slope, -M_PI * b->epsilon * b->radius * b->radius * b->rop / 100, 1e-12,
		  "rgd: slope of the cutting torque at the setpoint (closed form)");
	double wcr = st->critical_speed;
	printf("# rgd: critical bit speed %.6g rad/s (mode %d), growth at 10 rad/s %.4g 1/s\n", wcr,
	       st->critical_mode, creal(st->s[0]));
	CHECK(wcr > 0 && wcr < 40, "rgd: a critical speed inside the searched range");
	eng_ss_stability_free(st);
	if (!(wcr > 0 && wcr < 40))
		return;
	for (int side = 0; side < 2; side++) {
		double w = side ? 1.6 * wcr : 0.6 * wcr,
		       T = 0.5 * b->epsilon * b->radius * b->radius * 2 * M_PI * b->rop / w +
			   0.5 * b->mu * b->gamma * b->radius * b->radius * b->sigma * b->contact_length;
		eng_stickslip_params q = p;
		q.top_drive.speed = w + T / p.top_drive.kp;
		q.top_drive.ramp = 0.5;
		q.duration = 40;
		q.tolerance = 4e-3;
		eng_stickslip_result *r = NULL;
		rc = eng_stickslip_run_alloc(&m, &q, NULL, &r);
		CHECK(rc == ENG_OK, "rgd run (%s)", eng_strerror(rc));
		if (rc)
			continue;
		printf("# rgd %s critical: regime %d severity %.3g stuck %.3g mean %.4g (operating %.4g)\n",
		       side ? "above" : "below", r->summary.regime, r->summary.severity,
		       r->summary.stuck_fraction, r->summary.bit_speed_mean, w);
		if (side)
			CHECK(r->summary.regime == ENG_SS_SMOOTH, "rgd above the critical speed: smooth");
		else
			CHECK(r->summary.regime != ENG_SS_SMOOTH,
			      "rgd below the critical speed: oscillation grows");
		eng_stickslip_result_free(r);
	}
}

/* the Hann-windowed DFT amplitude of y - mean over samples [i0, i1) at f (Hz) */
static double amp_at(const double *t, const double *y, int i0, int i1, double f)
{
	double mean = 0, re = 0, im = 0;
	for (int i = i0; i < i1; i++)
		mean += y[i];
	mean /= i1 - i0;
	for (int i = i0; i < i1; i++) {
		double w = 0.5 - 0.5 * cos(2 * M_PI * (i - i0) / (i1 - 1 - i0));
		re += w * (y[i] - mean) * cos(2 * M_PI * f * t[i]);
		im -= w * (y[i] - mean) * sin(2 * M_PI * f * t[i]);
	}
	return sqrt(re * re + im * im);
}

/* The time simulation agrees with the stability analysis of the same model (issue 17): on the
 * Stribeck string of test_stribeck_stability with a PI drive (kp = 3 Z, a small integral action
 * ki, so that the steady state holds the setpoint), started in steady rotation at the setpoint
 * with a small rigid-body speed perturbation, the first mode's amplitude grows below the
 * analysis' critical speed and decays above it, at the analysis' growth rate Re(s_1); below it
 * the growth ends in stick-slip, above it the run stays smooth. */
static void test_steady_start(void)
{
	eng_section s;
	eng_model m;
	eng_stickslip_params p;
	double Z, wc;
	stribeck_setup(&s, &m, &p, &Z, &wc);
	p.top_drive.ki = 200;
	p.tolerance = 4e-3; /* one uniform section: the transport is exact at any cell size */
	eng_ss_stability *st = NULL;
	int rc = eng_stickslip_stability_alloc(&m, &p, 2, 3 * wc, NULL, &st);
	CHECK(rc == ENG_OK && st, "steady start: stability (%s)", eng_strerror(rc));
	if (rc)
		return;
	double wcr = st->critical_speed;
	eng_ss_stability_free(st);
	printf("# steady start: critical bit speed %.6g rad/s (damper-topped closed form %.6g)\n", wcr, wc);
	CHECK(wcr > 0.5 * wc && wcr < 2 * wc, "steady start: a critical speed near the closed form's");
	for (int side = 0; side < 2; side++) {
		double w = side ? 1.25 * wcr : 0.8 * wcr;
		p.top_drive.speed = w;
		st = NULL;
		rc = eng_stickslip_stability_alloc(&m, &p, 2, 0, NULL, &st);
		CHECK(rc == ENG_OK, "steady start: stability at %.4g rad/s (%s)", w, eng_strerror(rc));
		if (rc)
			continue;
		double g = creal(st->s[0]), f1 = cimag(st->s[0]) / (2 * M_PI);
		/* the drive's integral action adds a slow real root: overdamped, reported apart from the
		 * modes with no imaginary noise; against the rigid string's J s^2 + (kp + c_b) s + ki = 0
		 * (J = rho J_p L), whose elastic correction is O((s tau)^2) ~ 1e-2 here */
		double Jr = steel.density * polar(&s) * SB_L, cb = st->bit_slope, kk = p.top_drive.kp + cb;
		double sr = (-kk + sqrt(kk * kk - 4 * Jr * p.top_drive.ki)) / (2 * Jr);
		CHECK(st->noverdamped == 1 && cimag(st->s[0]) > 0 && cimag(st->s[1]) > cimag(st->s[0]),
		      "stability: the drive's real root is overdamped, not a mode (%d overdamped; modes at %.4g, "
		      "%.4g Hz)",
		      st->noverdamped, cimag(st->s[0]) / (2 * M_PI), cimag(st->s[1]) / (2 * M_PI));
		if (st->noverdamped == 1)
			CHECK_REL(st->overdamped[0], sr, 2e-2, "stability: the overdamped root (rigid-string closed form)");
		/* and no mode is lost on the way: the lowest is the damper-topped string's c / (4 L)
		 * (the integral action's ki / omega is 4 % of kp there: a ~1 % shift) */
		CHECK_REL(cimag(st->s[0]) / (2 * M_PI), sqrt(steel.shear_modulus / steel.density) / (4 * SB_L), 2e-2,
			  "stability: the lowest mode is the first of the damper-topped string (Hz)");
		eng_ss_stability_free(st);
		/* (i) the linear phase: a 1e-4 perturbation, the first mode's amplitude in two 8 s windows
		 * (Hann, the same length: the window's factor cancels in the ratio) */
		eng_stickslip_params q = p;
		q.initial = ENG_SS_INIT_STEADY;
		q.perturbation = 1e-4;
		q.duration = 16;
		q.output_interval = 0.004;
		eng_stickslip_result *r = NULL;
		rc = eng_stickslip_run_alloc(&m, &q, NULL, &r);
		CHECK(rc == ENG_OK, "steady start run (%s)", eng_strerror(rc));
		if (rc)
			continue;
		CHECK_REL(r->bit_speed[0], w * (1 + 1e-4), 1e-12, "steady start: the bit starts at (1 + perturbation) Omega");
		int h = r->nsamples / 2;
		double a1 = amp_at(r->time, r->bit_speed, 0, h, f1), a2 = amp_at(r->time, r->bit_speed, h, 2 * h, f1);
		double rate = log(a2 / a1) / (r->time[h] - r->time[0]);
		printf("# steady start %s critical (%.4g rad/s): first mode %.4f Hz, growth rate simulated %.6f, "
		       "analysis %.6f 1/s\n",
		       side ? "above" : "below", w, f1, rate, g);
		/* the reference is the exact eigenvalue; the run differs by the Stribeck law's curvature
		 * at a 1e-4 swing and the window's leakage of the other modes: 1 % of the rate */
		CHECK_ABS(rate, g, 0.01 * fabs(g), side ? "steady start above the critical speed: decays at Re(s_1)"
							 : "steady start below the critical speed: grows at Re(s_1)");
		eng_stickslip_result_free(r);
		/* (ii) the end state from a 1 % perturbation */
		q.perturbation = 1e-2;
		q.duration = 40;
		q.output_interval = 0.01;
		r = NULL;
		rc = eng_stickslip_run_alloc(&m, &q, NULL, &r);
		CHECK(rc == ENG_OK, "steady start run (%s)", eng_strerror(rc));
		if (rc)
			continue;
		printf("# steady start %s critical: regime %d severity %.3g stuck %.3g\n", side ? "above" : "below",
		       r->summary.regime, r->summary.severity, r->summary.stuck_fraction);
		if (side)
			CHECK(r->summary.regime == ENG_SS_SMOOTH && r->summary.severity < 1e-2,
			      "steady start above the critical speed: the 1 %% perturbation decays (severity %.2e)",
			      r->summary.severity);
		else
			CHECK(r->summary.regime == ENG_SS_STICK_SLIP,
			      "steady start below the critical speed: the 1 %% perturbation grows into stick-slip");
		eng_stickslip_result_free(r);
	}
	/* the unperturbed steady start is a fixed point of the discrete scheme (to rounding) */
	p.top_drive.speed = 1.25 * wcr;
	p.initial = ENG_SS_INIT_STEADY;
	p.perturbation = 0;
	p.duration = 5;
	eng_stickslip_result *r = NULL;
	rc = eng_stickslip_run_alloc(&m, &p, NULL, &r);
	if (rc == ENG_OK) {
		double d = 0;
		for (int i = 0; i < r->nsamples; i++)
			d = fmax(d, fabs(r->bit_speed[i] - p.top_drive.speed));
		CHECK(d <= 1e-12 * p.top_drive.speed, "steady start without perturbation stays steady (%.2e rad/s)", d);
		CHECK_REL(r->surface_torque[0], r->summary.rotating_friction_torque, 1e-9,
			  "steady start: the surface torque is the rotating torque (drive + bit)");
	}
	eng_stickslip_result_free(r);
	/* a drive without integral action has no steady state at the setpoint */
	p.top_drive.ki = 0;
	const char *f = NULL;
	CHECK(eng_stickslip_check(&m, &p, &f) == ENG_EINVAL && f && !strcmp(f, "initial"),
	      "steady start refused with ki = 0 at \"initial\"");
}

/* The coupled axial-torsional RGD model (Richard, Germay & Detournay 2007: M U'' = W - W_c - W_f
 * with the depth of cut n (U(t) - U(t - t_n)), t_n the state-dependent delay of the last 1/n
 * turn), against the uncoupled law of the same bit at the same steady cut. The steady cut of the
 * coupled model at Omega carries the WOB: d = (W - sigma a l) / (n zeta eps a), V = n d Omega /
 * (2 pi); the uncoupled model gets rop = V (and a WOB cap lifted out of the way: W enters it only
 * there in a vertical hole). (i) RGD's finding: the coupling is the root cause of stick-slip:
 * at a speed where the uncoupled string is stable (its analysis' critical speed lies below), the
 * coupled model with a realistic bit mass grows from a 1 % perturbation into stick-slip.
 * (ii) As the axial motion gets rigid (M -> inf: the bit advances at V whatever the cut) the
 * coupled run tends to the uncoupled one at first order in 1/M. */
static void rgd_coupled_setup(eng_section *s, eng_model *m, eng_stickslip_params *p, double Omega)
{
	double Z, wc;
	stribeck_setup(s, m, p, &Z, &wc);
	p->top_drive.ki = 200;
	p->top_drive.speed = Omega;
	p->initial = ENG_SS_INIT_STEADY;
	p->perturbation = 1e-2;
	p->duration = 15;
	p->output_interval = 0.005;
	p->tolerance = 4e-3;
	eng_ss_bit *b = &p->bit;
	memset(b, 0, sizeof *b);
	b->law = ENG_SS_BIT_DETOURNAY;
	b->radius = 0.108;
	b->epsilon = 5e7;
	b->zeta = 0.6;
	b->sigma = 6e7;
	b->contact_length = 1.2e-3;
	b->mu = 0.6;
	b->gamma = 1;
	b->blades = 4;
	b->wob = 2e4;
	double d = (b->wob - b->sigma * b->radius * b->contact_length) / (b->blades * b->zeta * b->epsilon * b->radius);
	b->rop = b->blades * d * Omega / (2 * M_PI);
}

static void test_rgd_coupled(void)
{
	eng_section s;
	eng_model m;
	eng_stickslip_params p;
	double Omega = 12;
	rgd_coupled_setup(&s, &m, &p, Omega);
	eng_stickslip_params u = p;
	u.bit.wob *= 10;
	eng_ss_stability *st = NULL;
	int rc = eng_stickslip_stability_alloc(&m, &u, 2, 5 * Omega, NULL, &st);
	CHECK(rc == ENG_OK, "rgd coupled: the uncoupled analysis (%s)", eng_strerror(rc));
	if (rc)
		return;
	printf("# rgd coupled: rop %.4g m/h; uncoupled critical speed %.4g rad/s, growth at %.0f rad/s %.4g 1/s\n",
	       p.bit.rop * 3600, st->critical_speed, Omega, creal(st->s[0]));
	CHECK(st->critical_speed < Omega && creal(st->s[0]) < 0,
	      "rgd coupled: the uncoupled string is stable at the speed tested");
	eng_ss_stability_free(st);
	eng_stickslip_result *ru = NULL, *rk = NULL;
	rc = eng_stickslip_run_alloc(&m, &u, NULL, &ru);
	CHECK(rc == ENG_OK && ru->summary.regime == ENG_SS_SMOOTH,
	      "rgd coupled: the uncoupled run decays (smooth, severity %.3g)", rc ? NAN : ru->summary.severity);
	p.bit.coupled = 1;
	p.bit.axial_mass = 5000;
	rc = eng_stickslip_run_alloc(&m, &p, NULL, &rk);
	CHECK(rc == ENG_OK && rk->summary.regime == ENG_SS_STICK_SLIP,
	      "rgd coupled (M = 5 t): the same string grows into stick-slip (stuck %.3g, severity %.3g)",
	      rc ? NAN : rk->summary.stuck_fraction, rc ? NAN : rk->summary.severity);
	eng_stickslip_result_free(rk);
	double dM[2], Ms[2] = {1e6, 1e7}, dev = 0;
	for (int i = 0; i < 2 && ru; i++) {
		rk = NULL;
		p.bit.axial_mass = Ms[i];
		rc = eng_stickslip_run_alloc(&m, &p, NULL, &rk);
		dM[i] = NAN;
		if (rc == ENG_OK && rk->nsamples == ru->nsamples) {
			dM[i] = 0;
			for (int j = 0; j < ru->nsamples; j++) {
				dM[i] = fmax(dM[i], fabs(rk->bit_speed[j] - ru->bit_speed[j]));
				dev = fmax(dev, fabs(ru->bit_speed[j] - Omega));
			}
		}
		eng_stickslip_result_free(rk);
	}
	printf("# rgd coupled -> uncoupled: max bit speed difference %.4g (M 1e6), %.4g (M 1e7) rad/s; the "
	       "uncoupled swing %.4g rad/s\n",
	       dM[0], dM[1], dev);
	/* first order in 1/M: a tenfold mass divides the difference by ~10 (5..20 allows the O(1/M^2)
	 * part); at 1e7 kg it is under 10 % of the response itself */
	CHECK(dM[0] / dM[1] > 5 && dM[0] / dM[1] < 20 && dM[1] < 0.1 * dev,
	      "rgd coupled: tends to the uncoupled depth-of-cut model as M -> inf, at first order in 1/M");
	eng_stickslip_result_free(ru);
}

/* (iii) the axial regenerative instability itself: with a bit of large rotary inertia (1e4 kg m2:
 * the rotation, hence the delay t0 = 2 pi / (n Omega), stays constant to ~1e-4) the depth of cut
 * obeys the delay equation M U'' = -k (U(t) - U(t - t0)), k = n zeta eps a, whose rightmost root
 * (Newton on M s^2 + k (1 - e^{-s t0}) = 0, written here) is unstable (RGD 2007). The coupled run
 * from a 1e-9 perturbation grows at its real part: the axial update takes the cut force of the
 * last step (first order in dt, an excess growth ~ |s|^2 dt / 2), so the rate is measured at two
 * time steps and Richardson-extrapolated; 1 % covers the delay's residual state dependence and
 * the O(dt^2) rest (observed 0.2 %). */
static void test_rgd_regenerative(void)
{
	eng_section s;
	eng_model m;
	eng_stickslip_params p;
	double Omega = 12, rate[2], tols[2] = {2e-3, 1e-3};
	rgd_coupled_setup(&s, &m, &p, Omega);
	m.bit.inertia = 1e4;
	p.bit.coupled = 1;
	p.bit.axial_mass = 5000;
	p.perturbation = 1e-9;
	p.duration = 2.25;
	p.output_interval = 5e-4;
	double k = p.bit.blades * p.bit.zeta * p.bit.epsilon * p.bit.radius, t0 = 2 * M_PI / (p.bit.blades * Omega);
	eng_cplx z = 7 + 43 * I;
	for (int it = 0; it < 50; it++) {
		eng_cplx f = p.bit.axial_mass * z * z + k * (1 - cexp(-z * t0));
		eng_cplx df = 2 * p.bit.axial_mass * z + k * t0 * cexp(-z * t0);
		z -= f / df;
	}
	double f = cimag(z) / (2 * M_PI);
	for (int i = 0; i < 2; i++) {
		p.tolerance = tols[i];
		eng_stickslip_result *r = NULL;
		int rc = eng_stickslip_run_alloc(&m, &p, NULL, &r);
		rate[i] = NAN;
		if (rc == ENG_OK) {
			int i0 = (int)lround(0.25 / p.output_interval), i1 = (int)lround(1.25 / p.output_interval);
			int i2 = r->nsamples - 1;
			double a1 = amp_at(r->time, r->bit_speed, i0, i1, f), a2 = amp_at(r->time, r->bit_speed, i1, i2, f);
			rate[i] = log(a2 / a1) / (r->time[i1] - r->time[i0]);
		}
		eng_stickslip_result_free(r);
	}
	double rich = 2 * rate[1] - rate[0];
	printf("# rgd regenerative: delay-equation root %.6f + %.6f i 1/s; simulated growth %.5f (dt tol 2e-3), "
	       "%.5f (1e-3), extrapolated %.5f\n",
	       creal(z), cimag(z), rate[0], rate[1], rich);
	CHECK(creal(z) > 0 && fabs(rate[1] - creal(z)) < fabs(rate[0] - creal(z)),
	      "rgd regenerative: the growth converges in dt towards the unstable delay-equation root");
	CHECK_REL(rich, creal(z), 1e-2, "rgd regenerative: growth rate (Richardson) = Re of the delay equation's root");
}

/* viscous damping: every mode of a uniformly damped string decays at c/(2 rho A) = c_t/(2 rho J),
 * the decay rate of the modal kinds' damping model (bar.h); measured on the first mode's
 * amplitude in two windows of the ring-down */
static void test_damping(void)
{
	eng_section s[1] = {sec(1500, 5 * IN, 4.276 * IN)};
	eng_model m = {.nsections = 1, .sections = s};
	m.damping.model = ENG_DAMP_VISCOUS;
	m.damping.coefficient = 30;
	eng_stickslip_params p = base_params();
	p.top_drive.speed = 0.1;
	p.duration = 32;
	p.output_interval = 0.004;
	p.tolerance = 2e-3;
	eng_stickslip_result *r = NULL;
	int st = eng_stickslip_run_alloc(&m, &p, NULL, &r);
	CHECK(st == ENG_OK, "damping: run (%s)", eng_strerror(st));
	if (st)
		return;
	double f1 = sqrt(steel.shear_modulus / steel.density) / (4 * 1500); /* fixed-free */
	int h = r->nsamples / 2;
	double a1 = amp_at(r->time, r->bit_speed, 0, h, f1), a2 = amp_at(r->time, r->bit_speed, h, 2 * h, f1);
	double rate = log(a1 / a2) / (r->time[h] - r->time[0]);
	CHECK_REL(rate, 30 / (2 * steel.density * area(&s[0])), 2e-3,
		  "damping: first-mode decay rate c/(2 rho A) (lumped dampers O(dx^2), window leakage)");
	eng_stickslip_result_free(r);
}

/* soft torque: kp = Z, ki = J_td omega_1^2 (omega_1 = pi c / (2 L), fixed-free, massless bit)
 * make the drive a matched damper at the first mode; on the Stribeck string it must lower the
 * critical speed of the near-stiff PI drive */
static void test_soft_torque(void)
{
	eng_section s;
	eng_model m;
	eng_stickslip_params p;
	double Z, wc, c = sqrt(steel.shear_modulus / steel.density);
	stribeck_setup(&s, &m, &p, &Z, &wc);
	p.top_drive = (eng_ss_top_drive){ENG_SS_TD_PI, 2900, 5, 38000, 100000, 1};
	p.bit.wob = 1e5;
	eng_ss_stability *a = NULL, *b = NULL;
	int r1 = eng_stickslip_stability_alloc(&m, &p, 2, 60, NULL, &a);
	p.top_drive.type = ENG_SS_TD_SOFT_TORQUE;
	int r2 = eng_stickslip_stability_alloc(&m, &p, 2, 60, NULL, &b);
	CHECK(r1 == ENG_OK && r2 == ENG_OK, "soft torque: stability (%s, %s)", eng_strerror(r1),
	      eng_strerror(r2));
	if (!r1 && !r2) {
		printf("# soft torque: critical speed PI %.4g rad/s, soft torque %.4g rad/s\n",
		       a->critical_speed, b->critical_speed);
		CHECK(b->critical_speed < a->critical_speed,
		      "soft torque lowers the critical speed of the stiff PI drive");
	}
	eng_ss_stability_free(a);
	eng_ss_stability_free(b);
	p.duration = 0.01;
	eng_stickslip_result *r = NULL;
	int rc = eng_stickslip_run_alloc(&m, &p, NULL, &r);
	CHECK(rc == ENG_OK, "soft torque: run (%s)", eng_strerror(rc));
	if (!rc) {
		double w1 = M_PI * c / (2 * SB_L);
		CHECK_REL(r->soft_kp, Z, 1e-12, "soft torque: kp = Z of the top section");
		CHECK_REL(r->soft_ki, 2900 * w1 * w1, 1e-9,
			  "soft torque: ki = J_td omega_1^2 (closed-form omega_1)");
	}
	eng_stickslip_result_free(r);
}

int main(void)
{
	test_ring();
	test_damping();
	test_stribeck_stability();
	test_statics();
	test_convergence();
	test_aarsnes_shor();
	test_detournay();
	test_steady_start();
	test_rgd_coupled();
	test_rgd_regenerative();
	test_soft_torque();
	test_bad_input();
	return check_done();
}
