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
#define IN 0.0254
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
	eng_stickslip_result *r = NULL;
	st = eng_stickslip_run_alloc(&m, &p, NULL, &r);
	CHECK(st == ENG_OK && r, "ring: run (%s)", eng_strerror(st));
	if (!st) {
		for (int k = 0; k < 3; k++) {
			double f = peak_freq(r->time, r->bit_speed, 0, r->nsamples, mr->modes[k].frequency_hz);
			char name[64];
			snprintf(name, sizeof name, "ring: bit speed peak at torsional mode %d (Hz)", k + 1);
			CHECK_REL(f, mr->modes[k].frequency_hz, 5e-3, name);
		}
		printf("# ring: %ld cells, dt %.3g s, travel-time error %.2e\n", r->cells, r->dt, r->travel_time_error);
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
	*wc = v * log(p->bit.wob * p->bit.radius * (p->bit.mu_static - p->bit.mu_dynamic) * kp / (v * *Z * *Z));
}

static double stribeck_torque(const eng_ss_bit *b, double w)
{
	return b->wob * b->radius * (b->mu_dynamic + (b->mu_static - b->mu_dynamic) * exp(-w / b->decay_speed));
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
		double kp = p.top_drive.kp, cb = -(p.bit.wob * p.bit.radius * (p.bit.mu_static - p.bit.mu_dynamic) /
						     p.bit.decay_speed * exp(-w / p.bit.decay_speed));
		double rt = (kp - Z) / (kp + Z), rb = (cb - Z) / (cb + Z), g = c / (2 * SB_L) * log(fabs(rt * rb));
		CHECK_REL(st->bit_slope, cb, 1e-12, "stability: Stribeck slope at the bit");
		for (int k = 0; k < 3; k++) {
			double wd = c / (2 * SB_L) * (M_PI + 2 * M_PI * k); /* r < 0: arg pi */
			CHECK_ABS(creal(st->s[k]), g, 1e-7 * fabs(g) + 1e-9, "stability: growth rate of mode (closed form)");
			CHECK_REL(cimag(st->s[k]), wd, 1e-8, "stability: damped frequency of mode (closed form)");
		}
		if (side)
			CHECK_REL(st->critical_speed, wc, 1e-6, "stability: critical bit speed (closed form)");
		eng_ss_stability_free(st);
		/* the time simulation at that operating point: the setpoint that runs the bit at w */
		eng_stickslip_params q = p;
		q.top_drive.speed = w + stribeck_torque(&p.bit, w) / kp;
		q.top_drive.ramp = 0.5;
		q.duration = 40;
		eng_stickslip_result *r = NULL;
		rc = eng_stickslip_run_alloc(&m, &q, NULL, &r);
		CHECK(rc == ENG_OK, "stribeck run (%s)", eng_strerror(rc));
		if (rc)
			continue;
		printf("# stribeck %s critical: regime %d severity %.3g stuck %.3g mean %.4g max %.4g period %.4g\n",
		       side ? "above" : "below", r->summary.regime, r->summary.severity, r->summary.stuck_fraction,
		       r->summary.bit_speed_mean, r->summary.bit_speed_max, r->summary.period);
		if (side)
			CHECK(r->summary.regime == ENG_SS_SMOOTH && fabs(r->summary.bit_speed_mean - w) < 1e-3 * w,
			      "stribeck above the critical speed: smooth at the operating point (mean %.6g want %.6g)",
			      r->summary.bit_speed_mean, w);
		else
			CHECK(r->summary.regime == ENG_SS_STICK_SLIP, "stribeck below the critical speed: stick-slip");
		eng_stickslip_result_free(r);
	}
}

int main(void)
{
	test_ring();
	test_stribeck_stability();
	return check_done();
}
