/* tests/engine/test_whirlid.c: whirl identification from synthetic downhole logs (thesis ch. 7)
 * and the zero-phase Butterworth filter it rests on. The log generator below is independent of
 * the identification: it moves the bit by the kinematics of eq. 7.1 (whirl angle integrated,
 * so the regime may change during the log), differentiates it (eq. 7.2) and projects the
 * acceleration on the rotating bit axes, and for the contact sensors intersects each sensor's
 * ray with the hole circle (eq. 7.23 solved for the distance), then passes the distance through
 * a nonlinear calibration curve (Fig. 7.1). It adds white noise, random shocks, unrelated
 * vibrations above the low-pass band and sensor offsets (eq. 7.17), and for the contact
 * sensors an oval hole (content at twice the rotation speed) and mounting offsets. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "filter.h"
#include "whirlid.h"

#define TWO_PI (2.0 * M_PI)

/* ---- deterministic random numbers (splitmix64, Box-Muller) --------------------------- */
static uint64_t rng_state;
static double urand(void)
{
	uint64_t z = (rng_state += 0x9e3779b97f4a7c15ULL);
	z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
	z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
	z ^= z >> 31;
	return ((double)(z >> 11) + 0.5) / 9007199254740992.0;
}
static double grand(void)
{
	return sqrt(-2.0 * log(urand())) * cos(TWO_PI * urand());
}

/* ---- the log generator ----------------------------------------------------------------- */
typedef struct {
	double fs, duration;
	double rot_hz;		      /* omega / 2 pi */
	double whirl_hz, radius;      /* Omega / 2 pi and Delta R before t_switch */
	double whirl_hz2, radius2;    /* after t_switch */
	double t_switch;	      /* > duration: one regime */
	double R1;		      /* accelerometer radius */
	double noise;		      /* white noise, m/s^2 (standard deviation) */
	double shock_rate, shock_amp; /* random half-sine shocks: per second, m/s^2 */
	double shock_len;	      /* s (0: 2 ms) */
	double vib_hz[2], vib_amp[2]; /* unrelated vibrations (above the low-pass band) */
	double off1, off2, offy;      /* accelerometer offsets (eq. 7.17, 7.18) */
	/* contact sensors */
	int nsensors;
	double angle_deg[8];
	double bit_radius, hole_radius;
	double cal_v0, cal_vmud, cal_d0; /* output = v0 exp(-d / d0) + vmud */
	double out_noise;		 /* on the raw output */
	double hole_ovality;		 /* the hole radius varies by this times cos 2 theta_h */
	double sensor_offset[8];	 /* mounting errors of the gauge distance (m) */
	uint64_t seed;
} gen_spec;

typedef struct {
	size_t n;
	double *t, *ax1, *ax2, *ay;
	double *s[8]; /* raw contact sensor outputs */
	double *d[8]; /* true distances (for reference) */
} gen_log;

static void gen_free(gen_log *g)
{
	free(g->t);
	free(g->ax1);
	free(g->ax2);
	free(g->ay);
	for (int i = 0; i < 8; i++) {
		free(g->s[i]);
		free(g->d[i]);
	}
}

static double calib(const gen_spec *p, double d)
{
	return p->cal_v0 * exp(-d / p->cal_d0) + p->cal_vmud;
}

static gen_log generate(const gen_spec *p)
{
	gen_log g = {0};
	size_t n = (size_t)llround(p->duration * p->fs);
	g.n = n;
	g.t = malloc(n * sizeof(double));
	g.ax1 = malloc(n * sizeof(double));
	g.ax2 = malloc(n * sizeof(double));
	g.ay = malloc(n * sizeof(double));
	for (int i = 0; i < p->nsensors; i++) {
		g.s[i] = malloc(n * sizeof(double));
		g.d[i] = malloc(n * sizeof(double));
	}
	rng_state = p->seed;
	double w = TWO_PI * p->rot_hz, thw = 0.3; /* whirl angle, integrated */
	double shock_left = 0, shock_a = 0, shock_len = p->shock_len > 0 ? p->shock_len : 0.002;
	double vph[2] = {urand() * TWO_PI, urand() * TWO_PI};
	for (size_t i = 0; i < n; i++) {
		double t = (double)i / p->fs;
		int late = t >= p->t_switch;
		double W = TWO_PI * (late ? p->whirl_hz2 : p->whirl_hz);
		double dR = late ? p->radius2 : p->radius;
		double thr = w * t; /* bit rotation angle */
		if (i)
			thw += W / p->fs;
		g.t[i] = t;
		/* eq. 7.2 in the hole frame for a point (r_c, theta_c) of the bit, then projected on
		 * the bit axes X_b (angle thr) and Y_b (thr + 90 deg). */
		double acx[3], acy[3];
		double rc[3] = {p->R1, p->R1, 0.0}, tc[3] = {0.0, M_PI, 0.0};
		for (int k = 0; k < 3; k++) {
			double X = -dR * W * W * cos(thw) - rc[k] * w * w * cos(tc[k] + thr);
			double Y = -dR * W * W * sin(thw) - rc[k] * w * w * sin(tc[k] + thr);
			acx[k] = X * cos(thr) + Y * sin(thr);
			acy[k] = -X * sin(thr) + Y * cos(thr);
		}
		/* shocks: Poisson arrivals, half-sine pulses */
		double sh = 0;
		if (shock_left <= 0 && urand() < p->shock_rate / p->fs) {
			shock_left = shock_len;
			shock_a = p->shock_amp * (urand() < 0.5 ? -1 : 1);
		}
		if (shock_left > 0) {
			sh = shock_a * sin(M_PI * (shock_len - shock_left) / shock_len);
			shock_left -= 1.0 / p->fs;
		}
		double vib = 0;
		for (int k = 0; k < 2; k++)
			vib += p->vib_amp[k] * sin(TWO_PI * p->vib_hz[k] * t + vph[k]);
		g.ax1[i] = acx[0] + p->off1 + p->noise * grand() + sh + vib;
		g.ax2[i] = acx[1] + p->off2 + p->noise * grand() + 0.8 * sh - vib;
		g.ay[i] = acy[2] + p->offy + p->noise * grand() - 0.6 * sh + 0.5 * vib;
		/* contact sensors: distance along the sensor's radial ray to the hole circle */
		double bx = dR * cos(thw), by = dR * sin(thw);
		for (int k = 0; k < p->nsensors; k++) {
			double a = p->angle_deg[k] * M_PI / 180.0 + thr;
			double ux = cos(a), uy = sin(a);
			double bu = bx * ux + by * uy;
			double s = -bu + sqrt(bu * bu + p->hole_radius * p->hole_radius - dR * dR);
			/* an oval hole: the wall point at hole-frame angle th lies at
			 * R_h + e cos 2 th (e << R_h, so the ray's length changes by as much) */
			double th = atan2(by + s * uy, bx + s * ux);
			double d = s + p->hole_ovality * cos(2 * th) - p->bit_radius + p->sensor_offset[k];
			g.d[k][i] = d;
			g.s[k][i] = calib(p, d) + p->out_noise * grand();
		}
	}
	return g;
}

/* A base spectrum of conditions like sec. 7.5: 1 kHz sampling, 20 s, R1 = 0.1 m, 8 contact
 * sensors irregularly spaced round a 100 mm bit in a 104.5 mm hole. */
static gen_spec base_spec(void)
{
	gen_spec p = {0};
	p.fs = 1000;
	p.duration = 20;
	p.t_switch = 1e9;
	p.R1 = 0.1;
	p.noise = 3.0;
	p.shock_rate = 2.0;
	p.shock_amp = 60.0;
	p.vib_hz[0] = 95.3;
	p.vib_amp[0] = 6.0;
	p.vib_hz[1] = 161.7;
	p.vib_amp[1] = 4.0;
	p.off1 = 0.42;
	p.off2 = -0.31;
	p.offy = 0.77;
	p.nsensors = 8;
	double ang[8] = {0, 41, 87, 133, 182, 229, 274, 318};
	memcpy(p.angle_deg, ang, sizeof ang);
	p.bit_radius = 0.1;
	p.hole_radius = 0.1045;
	p.cal_v0 = 5.0;
	p.cal_vmud = 0.2;
	p.cal_d0 = 0.002;
	p.out_noise = 0.002;
	p.hole_ovality = 0.00015;
	double so[8] = {4e-5, -3e-5, 2e-5, -5e-5, 1e-5, 3e-5, -2e-5, 0};
	memcpy(p.sensor_offset, so, sizeof so);
	p.seed = 20261212;
	return p;
}

/* The calibration table the sensor maker would give: 31 points of the curve, 0 to 15 mm. */
#define NCAL 31
static void cal_table(const gen_spec *p, double *out, double *dist)
{
	for (int i = 0; i < NCAL; i++) {
		dist[i] = 0.015 * i / (NCAL - 1);
		out[i] = calib(p, dist[i]);
	}
}

static eng_whirlid_accel accel_of(const gen_log *g, const gen_spec *p, double lowpass)
{
	eng_whirlid_accel a = {.n = g->n,
			       .time = g->t,
			       .ax1 = g->ax1,
			       .ax2 = g->ax2,
			       .ay = g->ay,
			       .accelerometer_radius = p->R1,
			       .lowpass_hz = lowpass};
	return a;
}

/* Tolerances: the acceptance of the identification (rotation speed 1 %, whirl speed 2 %, whirl
 * radius 5 %). What they must absorb in these logs: accelerometer offsets of up to 0.3 m/s^2
 * between ax1 and ax2 bias omega^2 by (o2 - o1) / 2 R1, 0.1 to 0.2 % of omega; white noise and
 * shocks leave about 1 m/s^2 after the low-pass, which moves the median magnitude of eq. 7.14
 * by sigma^2 / 2A, under 1 % of A; the contact sensors' mounting offsets (50 um) and the oval
 * hole (150 um) move the fitted centre by less than 2 % of the 3-4.5 mm whirl radius. */
#define TOL_ROT	   0.01
#define TOL_WHIRL  0.02
#define TOL_RADIUS 0.05

static void check_accel_case_lp(const char *name, gen_spec p, eng_whirl_regime want, double lowpass)
{
	gen_log g = generate(&p);
	eng_whirlid_accel a = accel_of(&g, &p, lowpass);
	eng_whirlid_result *r = NULL;
	char why[ENG_WHIRLID_REASON];
	int rc = eng_whirlid_accelerometers(&a, NULL, NULL, &r, why, sizeof why);
	CHECK(rc == ENG_OK && r, "%s: accelerometer identification runs (%s)", name, why);
	if (r) {
		char buf[160];
		snprintf(buf, sizeof buf, "%s: rotation speed (eq. 7.9)", name);
		CHECK_REL(r->whole.rotation_speed_hz, p.rot_hz, TOL_ROT, buf);
		snprintf(buf, sizeof buf, "%s: whirl speed (eq. 7.11)", name);
		CHECK_REL(r->whole.whirl_speed_hz, p.whirl_hz, TOL_WHIRL, buf);
		CHECK(r->whole.regime == want, "%s: regime %s (want %s)", name,
		      eng_whirl_regime_name(r->whole.regime), eng_whirl_regime_name(want));
		if (want != ENG_WHIRL_FORWARD_SYNCHRONOUS) {
			snprintf(buf, sizeof buf, "%s: whirl radius (eq. 7.13-7.14, 7.18)", name);
			CHECK_REL(r->whole.whirl_radius_m, p.radius, TOL_RADIUS, buf);
			snprintf(buf, sizeof buf, "%s: whirl speed from the autospectrum", name);
			CHECK_REL(r->spectrum_whirl_speed_hz, p.whirl_hz, TOL_WHIRL, buf);
			/* eq. 7.15: pseudo-trajectory amplitude Delta R Omega^2 / (omega - Omega)^2 */
			double W = TWO_PI * p.whirl_hz, nu = TWO_PI * (p.rot_hz - p.whirl_hz);
			double want_amp = p.radius * W * W / (nu * nu), amp = 0;
			for (int b = 0; b < r->nperiod_bins; b++)
				amp = fmax(amp, hypot(r->pseudo_x[b], r->pseudo_y[b]));
			snprintf(buf, sizeof buf, "%s: pseudo-trajectory radius (eq. 7.15)", name);
			CHECK_REL(amp, want_amp, TOL_RADIUS, buf);
			/* eq. 7.19-7.20: the averaged period against the noise-free a_xb, a_yb of eq.
			 * 7.10 at the bin centres (the generator starts its whirl angle at 0.3 rad). */
			double A = p.radius * W * W, err = 0;
			for (int b = 0; b < r->nperiod_bins; b++) {
				double tb = (b + 0.5) / r->nperiod_bins * r->period_s;
				double psi = nu * tb - 0.3;
				double ex = -A * cos(psi), ey = A * sin(psi);
				err += (r->avg_x[b] - ex) * (r->avg_x[b] - ex) +
				       (r->avg_y[b] - ey) * (r->avg_y[b] - ey);
			}
			err = sqrt(err / r->nperiod_bins);
			/* Tolerance 3 % of the amplitude: white noise left after N periods is
			 * sigma / sqrt(samples per bin) ~ 1 m/s^2 / sqrt(150) ~ 0.6 % of A. */
			CHECK(r->nperiod_bins > 0 && err < 0.03 * A,
			      "%s: time-domain average over %d periods matches eq. 7.10 (rms %.3g of "
			      "amplitude %.3g)",
			      name, r->periods_averaged, err, A);
		}
	}
	eng_whirlid_result_free(r);
	gen_free(&g);
}

static void check_accel_case(const char *name, gen_spec p, eng_whirl_regime want)
{
	check_accel_case_lp(name, p, want, 50.0);
}

static void check_contact_case(const char *name, gen_spec p, eng_whirl_regime want, int raw,
			       int rot_from_accel)
{
	gen_log g = generate(&p);
	double co[NCAL], cd[NCAL];
	cal_table(&p, co, cd);
	double ang[8];
	for (int k = 0; k < p.nsensors; k++)
		ang[k] = p.angle_deg[k] * M_PI / 180.0;
	eng_whirlid_accel a = accel_of(&g, &p, 50.0);
	eng_whirlid_contact c = {.n = g.n,
				 .time = g.t,
				 .nsensors = p.nsensors,
				 .sensor = (const double *const *)(raw ? g.s : g.d),
				 .angle = ang,
				 .bit_radius = p.bit_radius,
				 .ncalibration = raw ? NCAL : 0,
				 .cal_output = co,
				 .cal_distance = cd,
				 .rotation_speed_hz = rot_from_accel ? 0 : p.rot_hz,
				 .accel = rot_from_accel ? &a : NULL};
	eng_whirlid_result *r = NULL;
	char why[ENG_WHIRLID_REASON];
	int rc = eng_whirlid_contact_sensors(&c, NULL, NULL, &r, why, sizeof why);
	CHECK(rc == ENG_OK && r, "%s: contact-sensor identification runs (%s)", name, why);
	if (r) {
		char buf[160];
		if (rot_from_accel) {
			snprintf(buf, sizeof buf, "%s: rotation speed from the accelerometers", name);
			CHECK_REL(r->whole.rotation_speed_hz, p.rot_hz, TOL_ROT, buf);
		}
		snprintf(buf, sizeof buf, "%s: whirl speed (eq. 7.27)", name);
		CHECK_REL(r->whole.whirl_speed_hz, p.whirl_hz, TOL_WHIRL, buf);
		snprintf(buf, sizeof buf, "%s: whirl radius (eq. 7.26)", name);
		CHECK_REL(r->whole.whirl_radius_m, p.radius, TOL_RADIUS, buf);
		/* The hole radius: 1 %, the fit sees the hole through 8 points of 0.1 mm noise. */
		snprintf(buf, sizeof buf, "%s: hole radius (eq. 7.25)", name);
		CHECK_REL(r->whole.hole_radius_m, p.hole_radius, 0.01, buf);
		CHECK(r->whole.regime == want, "%s: regime %s (want %s)", name,
		      eng_whirl_regime_name(r->whole.regime), eng_whirl_regime_name(want));
		if (want != ENG_WHIRL_FORWARD_SYNCHRONOUS) {
			snprintf(buf, sizeof buf, "%s: hitting frequency N0 (eq. 7.21-7.22)", name);
			CHECK_REL(r->spectrum_peak_hz, fabs(p.rot_hz - p.whirl_hz), TOL_WHIRL, buf);
			snprintf(buf, sizeof buf, "%s: whirl speed from the hitting frequency", name);
			CHECK_REL(r->spectrum_whirl_speed_hz, p.whirl_hz, TOL_WHIRL, buf);
		} else {
			/* Synchronous: the hole centre is a fixed point in the bit frame (Fig. 7.4c):
			 * its trace stays within 10 % of Delta R of its first point. */
			double spread = 0;
			for (size_t j = 0; j < r->ntrace; j++)
				spread = fmax(spread, hypot(r->trace_x[j] - r->trace_x[0],
							    r->trace_y[j] - r->trace_y[0]));
			CHECK(spread < 0.1 * p.radius,
			      "%s: hole centre fixed in the bit frame "
			      "(spread %.3g m)",
			      name, spread);
		}
		/* Rolling on the wall (d = 0), the output noise pushes about half the contact
		 * instants past the table's end; they are clamped to d = 0 and counted. */
		if (raw)
			CHECK(r->calibration_clamped < g.n * (size_t)p.nsensors / 20,
			      "%s: few outputs outside the calibration (%zu clamped)", name,
			      r->calibration_clamped);
	}
	eng_whirlid_result_free(r);
	gen_free(&g);
}

/* The regime changes half-way (backward, then synchronous forward): the windows show it. */
static void check_regime_change(void)
{
	gen_spec p = base_spec();
	p.rot_hz = 470.0 / 60.0;
	p.whirl_hz = p.rot_hz - 18.5;
	p.radius = 0.0032;
	p.whirl_hz2 = p.rot_hz;
	p.radius2 = 0.002;
	p.t_switch = 10.0;
	p.off1 = p.off2 = p.offy = 0;
	gen_log g = generate(&p);
	eng_whirlid_accel a = accel_of(&g, &p, 50.0);
	eng_whirlid_options o = {.window_s = 2.0};
	double ang[8];
	for (int k = 0; k < p.nsensors; k++)
		ang[k] = p.angle_deg[k] * M_PI / 180.0;
	double co[NCAL], cd[NCAL];
	cal_table(&p, co, cd);
	eng_whirlid_contact c = {.n = g.n,
				 .time = g.t,
				 .nsensors = p.nsensors,
				 .sensor = (const double *const *)g.s,
				 .angle = ang,
				 .bit_radius = p.bit_radius,
				 .ncalibration = NCAL,
				 .cal_output = co,
				 .cal_distance = cd,
				 .rotation_speed_hz = p.rot_hz};
	for (int method = 0; method < 2; method++) {
		eng_whirlid_result *r = NULL;
		char why[ENG_WHIRLID_REASON];
		int rc = method ? eng_whirlid_contact_sensors(&c, &o, NULL, &r, why, sizeof why)
				: eng_whirlid_accelerometers(&a, &o, NULL, &r, why, sizeof why);
		const char *mn = method ? "contact" : "accelerometers";
		CHECK(rc == ENG_OK && r && r->nwindows == 10, "regime change (%s): 10 windows of 2 s (%s)",
		      mn, why);
		if (!r)
			continue;
		int ok_early = 1, ok_late = 1;
		double worst = 0;
		for (int k = 0; k < r->nwindows; k++) {
			const eng_whirlid_window *w = &r->windows[k];
			int late = w->t_start >= p.t_switch - 1e-9;
			double want = late ? p.whirl_hz2 : p.whirl_hz;
			worst = fmax(worst, fabs(w->whirl_speed_hz - want) / fabs(want));
			if (late)
				ok_late &= w->regime == ENG_WHIRL_FORWARD_SYNCHRONOUS;
			else
				ok_early &= w->regime == ENG_WHIRL_BACKWARD;
		}
		CHECK(ok_early, "regime change (%s): windows before 10 s are backward", mn);
		CHECK(ok_late, "regime change (%s): windows after 10 s are forward synchronous", mn);
		CHECK(worst < TOL_WHIRL,
		      "regime change (%s): each window's whirl speed within 2 %% "
		      "(worst %.3g)",
		      mn, worst);
		eng_whirlid_result_free(r);
	}
	gen_free(&g);
}

/* ---- bad input: an engine status with a reason -------------------------------------- */
static void check_bad_input(void)
{
	gen_spec p = base_spec();
	p.duration = 4;
	p.rot_hz = 4.5;
	p.whirl_hz = -6.1;
	p.radius = 0.003;
	gen_log g = generate(&p);
	double ang[8];
	for (int k = 0; k < 8; k++)
		ang[k] = p.angle_deg[k] * M_PI / 180.0;
	double co[NCAL], cd[NCAL];
	cal_table(&p, co, cd);
	char why[ENG_WHIRLID_REASON];
	eng_whirlid_result *r = NULL;
	eng_whirlid_contact c = {.n = g.n,
				 .time = g.t,
				 .nsensors = 2,
				 .sensor = (const double *const *)g.s,
				 .angle = ang,
				 .bit_radius = p.bit_radius,
				 .ncalibration = NCAL,
				 .cal_output = co,
				 .cal_distance = cd,
				 .rotation_speed_hz = p.rot_hz};
	int rc = eng_whirlid_contact_sensors(&c, NULL, NULL, &r, why, sizeof why);
	CHECK(rc == ENG_EINVAL && !r && strstr(why, "at least 3"), "two contact sensors: EINVAL (%s)", why);

	double ang2[8];
	memcpy(ang2, ang, sizeof ang);
	ang2[5] = ang2[1] + TWO_PI;
	c.nsensors = 8;
	c.angle = ang2;
	rc = eng_whirlid_contact_sensors(&c, NULL, NULL, &r, why, sizeof why);
	CHECK(rc == ENG_EINVAL && strstr(why, "same angle"), "a sensor angle repeated: EINVAL (%s)", why);
	c.angle = ang;

	double co2[NCAL];
	memcpy(co2, co, sizeof co);
	co2[12] = co2[10]; /* the curve turns back */
	c.cal_output = co2;
	rc = eng_whirlid_contact_sensors(&c, NULL, NULL, &r, why, sizeof why);
	CHECK(rc == ENG_EINVAL && strstr(why, "not strictly monotonic"),
	      "a calibration that is not monotonic: EINVAL (%s)", why);
	c.cal_output = co;

	c.rotation_speed_hz = 0;
	rc = eng_whirlid_contact_sensors(&c, NULL, NULL, &r, why, sizeof why);
	CHECK(rc == ENG_EINVAL && strstr(why, "rotation speed"),
	      "contact sensors with no rotation speed: EINVAL (%s)", why);
	c.rotation_speed_hz = p.rot_hz;

	eng_whirlid_accel a = accel_of(&g, &p, 50.0);
	a.ay = NULL;
	rc = eng_whirlid_accelerometers(&a, NULL, NULL, &r, why, sizeof why);
	CHECK(rc == ENG_EINVAL && strstr(why, "ay is missing"), "a missing channel: EINVAL (%s)", why);

	a = accel_of(&g, &p, 0.5); /* 3 fs / fc = 6000 padding samples on each side of 4000 */
	rc = eng_whirlid_accelerometers(&a, NULL, NULL, &r, why, sizeof why);
	CHECK(rc == ENG_EINVAL && strstr(why, "too short"), "a log too short for the low-pass: EINVAL (%s)",
	      why);

	a = accel_of(&g, &p, 600.0);
	rc = eng_whirlid_accelerometers(&a, NULL, NULL, &r, why, sizeof why);
	CHECK(rc == ENG_EINVAL && strstr(why, "Nyquist"), "a cutoff above Nyquist: EINVAL (%s)", why);

	a = accel_of(&g, &p, 50.0);
	double *tt = malloc(g.n * sizeof(double));
	memcpy(tt, g.t, g.n * sizeof(double));
	tt[1000] += 0.5 / p.fs;
	a.time = tt;
	rc = eng_whirlid_accelerometers(&a, NULL, NULL, &r, why, sizeof why);
	CHECK(rc == ENG_EINVAL && strstr(why, "uniformly"), "an irregular time base: EINVAL (%s)", why);
	free(tt);

	/* A non-finite sample is refused naming its channel and index, wherever it lies: the
	 * first and the last sample, either side of a multiple of 4096 (the blocks of the check),
	 * NaN and both infinities; the same channel with all samples finite again is accepted. */
	{
		gen_spec p9 = p;
		p9.duration = 9; /* 9000 samples: past two blocks */
		gen_log g9 = generate(&p9);
		c.n = g9.n;
		c.time = g9.t;
		c.sensor = (const double *const *)g9.s;
		double *bad = malloc(g9.n * sizeof(double));
		const size_t at[5] = {0, 4095, 4096, 8191, g9.n - 1};
		const double val[5] = {NAN, INFINITY, -INFINITY, NAN, INFINITY};
		int all = 1;
		for (int k = 0; k < 5; k++) {
			char want[64];
			memcpy(bad, g9.ay, g9.n * sizeof(double));
			bad[at[k]] = val[k];
			a = accel_of(&g9, &p9, 50.0);
			a.ay = bad;
			rc = eng_whirlid_accelerometers(&a, NULL, NULL, &r, why, sizeof why);
			snprintf(want, sizeof want, "ay has a non-finite value at sample %zu", at[k]);
			if (rc != ENG_EINVAL || r || !strstr(why, want))
				all = 0;
			eng_whirlid_result_free(r);
			r = NULL;
			memcpy(bad, g9.s[3], g9.n * sizeof(double));
			bad[at[k]] = val[k];
			const double *sv[8];
			for (int j = 0; j < 8; j++)
				sv[j] = j == 3 ? bad : g9.s[j];
			eng_whirlid_contact cb = c;
			cb.sensor = sv;
			rc = eng_whirlid_contact_sensors(&cb, NULL, NULL, &r, why, sizeof why);
			if (rc != ENG_EINVAL || r || !strstr(why, "non-finite") ||
			    !strstr(why, want + strlen("ay has a non-finite value")))
				all = 0;
			eng_whirlid_result_free(r);
			r = NULL;
		}
		CHECK(all, "a NaN or infinite sample at 0, 4095, 4096, 8191, n - 1 (ay, a contact sensor): "
			   "EINVAL naming the sample (last: %s)",
		      why);
		memcpy(bad, g9.ay, g9.n * sizeof(double));
		a = accel_of(&g9, &p9, 50.0);
		a.ay = bad;
		rc = eng_whirlid_accelerometers(&a, NULL, NULL, &r, why, sizeof why);
		CHECK(rc == ENG_OK && r, "the same channel, all finite: accepted (%s)", why);
		eng_whirlid_result_free(r);
		r = NULL;
		free(bad);
		gen_free(&g9);
	}
	c.n = g.n;
	c.time = g.t;
	c.sensor = (const double *const *)g.s;

	a = accel_of(&g, &p, 50.0);
	a.ax1 = g.ax2;
	a.ax2 = g.ax1;
	rc = eng_whirlid_accelerometers(&a, NULL, NULL, &r, why, sizeof why);
	CHECK(rc == ENG_EINVAL && strstr(why, "swapped"), "ax1 and ax2 swapped: EINVAL (%s)", why);
	/* A raised cancel flag and a past deadline stop the job with their statuses. */
	volatile int cancel = 1;
	eng_control ctl = {.cancel = &cancel};
	a = accel_of(&g, &p, 50.0);
	rc = eng_whirlid_accelerometers(&a, NULL, &ctl, &r, why, sizeof why);
	CHECK(rc == ENG_ECANCEL && !r, "a raised cancel flag: ENG_ECANCEL (%d)", rc);
	eng_control late = {.deadline = eng_now() - 1.0};
	rc = eng_whirlid_contact_sensors(&c, NULL, &late, &r, why, sizeof why);
	CHECK(rc == ENG_ETIME && !r, "a past deadline: ENG_ETIME (%d)", rc);
	gen_free(&g);
}

/* ---- the filter ------------------------------------------------------------------------ */
static void check_filter(void)
{
	eng_butter f;
	int bad = eng_butter_design(4, 600, 1000, &f) == ENG_EINVAL &&
		  eng_butter_design(0, 50, 1000, &f) == ENG_EINVAL &&
		  eng_butter_design(4, -1, 1000, &f) == ENG_EINVAL;
	CHECK(bad, "butterworth: cutoff beyond Nyquist, order 0, negative cutoff rejected");
	/* The bilinear Butterworth's closed form: |H|^2 = 1 / (1 + (tan(pi f/fs) / tan(pi fc/fs))^2N). */
	for (int order = 1; order <= 6; order += 5) {
		eng_butter_design(order, 37.3, 1000, &f);
		double worst = 0;
		double fr[5] = {0.0, 10.0, 37.3, 80.0, 300.0};
		for (int k = 0; k < 5; k++) {
			double q = tan(M_PI * fr[k] / 1000) / tan(M_PI * 37.3 / 1000);
			double want = 1.0 / sqrt(1.0 + pow(q, 2.0 * order));
			worst = fmax(worst, fabs(eng_butter_gain(&f, fr[k]) - want));
		}
		/* 1e-12: the cascade's products round at 1e-16 per section */
		CHECK(worst < 1e-12, "butterworth order %d: gain matches the closed form (err %.2e)", order,
		      worst);
	}
	/* Zero phase: a 12 Hz tone through a 37.3 Hz order-4 filtfilt comes out in phase with
	 * gain |H|^2; a 90 Hz tone is attenuated by |H(90)|^2; a constant and a ramp pass. */
	eng_butter_design(4, 37.3, 1000, &f);
	size_t n = 5000, pad = eng_butter_padding(&f);
	double *x = malloc(n * sizeof(double)), *y = malloc(n * sizeof(double));
	double *w = malloc((n + 2 * pad) * sizeof(double));
	for (size_t i = 0; i < n; i++)
		x[i] = 2.0 + 0.001 * (double)i + sin(TWO_PI * 12.0 * i / 1000.0 + 0.4) +
		       0.7 * sin(TWO_PI * 90.0 * i / 1000.0);
	int rc = eng_butter_filtfilt(&f, n, x, y, w);
	double g12 = pow(eng_butter_gain(&f, 12.0), 2), g90 = pow(eng_butter_gain(&f, 90.0), 2);
	double worst = 0;
	for (size_t i = 0; i < n; i++) {
		double want = 2.0 + 0.001 * (double)i + g12 * sin(TWO_PI * 12.0 * i / 1000.0 + 0.4) +
			      0.7 * g90 * sin(TWO_PI * 90.0 * i / 1000.0);
		/* the ends carry the reflection's residual transient; judge 200 samples in */
		if (i >= 200 && i < n - 200)
			worst = fmax(worst, fabs(y[i] - want));
	}
	/* 1e-3: the tones' padded reflections are not exact continuations of the tones */
	CHECK(rc == ENG_OK && worst < 1e-3,
	      "filtfilt: zero phase, gain |H|^2, constant and ramp "
	      "kept (err %.2e)",
	      worst);
	rc = eng_butter_filtfilt(&f, 2 * pad, x, y, w);
	CHECK(rc == ENG_EINVAL, "filtfilt: a signal of 2 x padding samples is too short");
	free(x);
	free(y);
	free(w);
}

static void check_pchip(void)
{
	double x[6] = {0.1, 0.4, 0.5, 1.3, 2.0, 2.2}, y[6], d[6];
	for (int i = 0; i < 6; i++)
		y[i] = 3.0 - 1.7 * x[i];
	eng_pchip_slopes(6, x, y, d);
	double worst = 0;
	for (double q = 0.1; q <= 2.2; q += 0.013)
		worst = fmax(worst, fabs(eng_pchip_eval(6, x, y, d, q, NULL) - (3.0 - 1.7 * q)));
	/* exact in exact arithmetic (every slope equals the line's): round-off only */
	CHECK(worst < 1e-12, "pchip reproduces a straight line (err %.2e)", worst);
	/* Monotone data with a flat stretch and a jump: the interpolant never turns back. */
	double y2[6] = {0.0, 0.0, 0.05, 1.0, 1.02, 3.0};
	eng_pchip_slopes(6, x, y2, d);
	double prev = -1;
	int mono = 1, nodes = 1;
	for (double q = 0.1; q <= 2.2; q += 0.001) {
		double v = eng_pchip_eval(6, x, y2, d, q, NULL);
		mono &= v >= prev - 1e-15;
		prev = v;
	}
	for (int i = 0; i < 6; i++)
		nodes &= fabs(eng_pchip_eval(6, x, y2, d, x[i], NULL) - y2[i]) < 1e-14;
	CHECK(mono && nodes, "pchip: monotone data give a monotone interpolant through the nodes");
	size_t cl = 0;
	double v = eng_pchip_eval(6, x, y2, d, 5.0, &cl);
	CHECK(cl == 1 && v == 3.0, "pchip: beyond the table the end value, counted as clamped");
}

/* The logs: eq. 7.17 with white noise of 1-2 m/s^2, offsets up to 1 m/s^2, shocks
 * of 50-150 m/s^2 lasting 4-8 samples (which survive the low-pass), an unrelated vibration
 * above the band; forward synchronous (3 mm at 4.5 Hz), forward, backward and no whirl.
 * The regime, the rotation speed (1 %) and the whirl speed (2 %) must come back, and the
 * shocks must be counted. No whirl is generated with offsets of at most 0.1 m/s^2: a
 * constant bit-frame vector is a synchronous whirl or an offset, which accelerometers
 * cannot tell apart (whirlid.h), so larger offsets read as synchronous by design. */
static void check_robust_grid(void)
{
	static const double noise[] = {1.0, 2.0}, offs[] = {0.3, 1.0}, shocks[] = {50, 150};
	int bad = 0, runs = 0;
	for (int regime = 0; regime < 4; regime++)
		for (int a = 0; a < 2; a++)
			for (int b = 0; b < 2; b++)
				for (int c = 0; c < 2; c++) {
					gen_spec p = base_spec();
					p.seed = 7000 + 97 * regime + 13 * a + 5 * b + c;
					p.noise = noise[a];
					double o = regime == 3 ? 0.1 : offs[b];
					p.off1 = o;
					p.off2 = -0.7 * o;
					p.offy = 0.9 * o;
					p.shock_amp = shocks[c];
					p.shock_len = 0.004 + 0.004 * c;
					p.shock_rate = 1.5;
					p.vib_amp[1] = 0;
					eng_whirl_regime want;
					switch (regime) {
					case 0:
						p.rot_hz = p.whirl_hz = 4.5;
						p.radius = 0.003;
						want = ENG_WHIRL_FORWARD_SYNCHRONOUS;
						break;
					case 1:
						p.rot_hz = 3.7;
						p.whirl_hz = 6.2;
						p.radius = 0.0025;
						want = ENG_WHIRL_FORWARD;
						break;
					case 2:
						p.rot_hz = 470.0 / 60.0;
						p.whirl_hz = p.rot_hz - 18.5;
						p.radius = 0.0032;
						want = ENG_WHIRL_BACKWARD;
						break;
					default:
						p.rot_hz = 4.5;
						p.whirl_hz = 0;
						p.radius = 0;
						want = ENG_WHIRL_NONE;
						break;
					}
					gen_log g = generate(&p);
					eng_whirlid_accel ac = accel_of(&g, &p, 50.0);
					eng_whirlid_result *r = NULL;
					char why[ENG_WHIRLID_REASON];
					int rc = eng_whirlid_accelerometers(&ac, NULL, NULL, &r, why, sizeof why);
					int ok = rc == ENG_OK && r && r->whole.regime == want &&
						 fabs(r->whole.rotation_speed_hz - p.rot_hz) <= TOL_ROT * p.rot_hz &&
						 (want == ENG_WHIRL_NONE ||
						  fabs(r->whole.whirl_speed_hz - p.whirl_hz) <= TOL_WHIRL * fabs(p.whirl_hz)) &&
						 r->shocks_detected > 0;
					runs++;
					if (!ok) {
						bad++;
						CHECK(0,
						      "robust grid: %s, noise %g, offsets %g, shocks %g: got %s, "
						      "rotation %.4g Hz, whirl %.4g Hz, coherence %.3g, %zu shocks (%s)",
						      eng_whirl_regime_name(want), p.noise, o, p.shock_amp,
						      r ? eng_whirl_regime_name(r->whole.regime) : "error",
						      r ? r->whole.rotation_speed_hz : NAN, r ? r->whole.whirl_speed_hz : NAN,
						      r ? r->whole.coherence : NAN, r ? r->shocks_detected : 0, why);
					}
					if (r && want == ENG_WHIRL_FORWARD_SYNCHRONOUS)
						CHECK(r->whole.radius_includes_offsets,
						      "robust grid: the synchronous radius says it includes the offsets");
					eng_whirlid_result_free(r);
					gen_free(&g);
				}
	CHECK(bad == 0, "robust grid: %d logs, %d misread", runs, bad);
}

int main(void)
{
	check_robust_grid();
	check_filter();
	check_pchip();

	/* Test 2 of sec. 7.5 in spirit: 470 rpm, omega - Omega = 18.5 Hz, so Omega = -10.67 Hz
	 * (the thesis reads -10.6 Hz from 473 rpm measured). */
	gen_spec p = base_spec();
	p.rot_hz = 470.0 / 60.0;
	p.whirl_hz = p.rot_hz - 18.5;
	p.radius = 0.0032;
	check_accel_case("backward 470 rpm", p, ENG_WHIRL_BACKWARD);
	CHECK_ABS(p.whirl_hz, -10.6, 0.1, "sec. 7.5 test 2: the generated whirl is about -10.6 Hz");
	/* A cutoff at 23 Hz passes the 18.5 Hz whirl with |H|^2 = 0.85 (order 4): the radius comes
	 * back through the known gain (without it, 15 % short). The unrelated vibrations stay above. */
	check_accel_case_lp("backward 470 rpm, lowpass 23 Hz", p, ENG_WHIRL_BACKWARD, 23.0);
	/* A nonsynchronous forward whirl. */
	gen_spec q = base_spec();
	q.rot_hz = 3.7;
	q.whirl_hz = 6.2;
	q.radius = 0.0025;
	q.noise = 1.5;
	q.shock_amp = 20;
	check_accel_case("forward", q, ENG_WHIRL_FORWARD);
	/* Offsets larger than the whirl's own acceleration (6 m/s^2 against 3.8): the raw phase
	 * stops turning, the phase after eq. 7.18 does not. */
	gen_spec qo = q;
	qo.off1 = 5.0;
	qo.off2 = 5.3;
	qo.offy = -6.0;
	check_accel_case("forward, offsets above the whirl acceleration", qo, ENG_WHIRL_FORWARD);
	/* Test 1 of sec. 7.5: 270 rpm synchronous forward whirl. */
	gen_spec s = base_spec();
	s.rot_hz = 4.5;
	s.whirl_hz = 4.5;
	s.radius = 0.004;
	s.noise = 1.5;
	s.shock_amp = 20;
	check_accel_case("synchronous 270 rpm", s, ENG_WHIRL_FORWARD_SYNCHRONOUS);
	{ /* With no offsets the synchronous radius is the magnitude of the constant vector. */
		gen_spec s0 = s;
		s0.off1 = s0.off2 = s0.offy = 0;
		gen_log g = generate(&s0);
		eng_whirlid_accel a = accel_of(&g, &s0, 50.0);
		eng_whirlid_result *r = NULL;
		char why[ENG_WHIRLID_REASON];
		eng_whirlid_accelerometers(&a, NULL, NULL, &r, why, sizeof why);
		CHECK_REL(r ? r->whole.whirl_radius_m : NAN, s0.radius, TOL_RADIUS,
			  "synchronous, no offsets: whirl radius from accelerometers");
		eng_whirlid_result_free(r);
		gen_free(&g);
	}

	/* Contact sensors: raw outputs through the calibration, rotation speed given. */
	p.radius = p.hole_radius - p.bit_radius; /* backward whirl rolls on the wall */
	check_contact_case("contact backward 470 rpm", p, ENG_WHIRL_BACKWARD, 1, 0);
	check_contact_case("contact backward, rotation from accelerometers", p, ENG_WHIRL_BACKWARD, 1, 1);
	q.radius = 0.003;
	check_contact_case("contact forward", q, ENG_WHIRL_FORWARD, 1, 0);
	check_contact_case("contact synchronous 270 rpm", s, ENG_WHIRL_FORWARD_SYNCHRONOUS, 1, 0);
	check_contact_case("contact distances (no calibration)", p, ENG_WHIRL_BACKWARD, 0, 0);

	{ /* Three sensors suffice (eq. 7.24; sec. 7.5 uses sensors 1, 3 and 6). */
		gen_spec t3 = p;
		t3.nsensors = 3;
		t3.angle_deg[0] = 0;
		t3.angle_deg[1] = 87;
		t3.angle_deg[2] = 182;
		check_contact_case("contact backward, 3 sensors", t3, ENG_WHIRL_BACKWARD, 1, 0);
	}
	{ /* No whirl: the bit turns on the hole axis. Accelerometers without offsets (with them
	   * a synchronous whirl cannot be told from the offsets, see whirlid.h) and contact
	   * sensors both say none. */
		gen_spec z = base_spec();
		z.rot_hz = 4.5;
		z.whirl_hz = 0;
		z.radius = 0;
		z.off1 = z.off2 = z.offy = 0;
		gen_log g = generate(&z);
		eng_whirlid_accel a = accel_of(&g, &z, 50.0);
		eng_whirlid_result *r = NULL;
		char why[ENG_WHIRLID_REASON];
		eng_whirlid_accelerometers(&a, NULL, NULL, &r, why, sizeof why);
		CHECK(r && r->whole.regime == ENG_WHIRL_NONE && r->whole.coherence < 0.5,
		      "no whirl (accelerometers): regime none (%s, coherence %.3g)",
		      r ? eng_whirl_regime_name(r->whole.regime) : why, r ? r->whole.coherence : NAN);
		CHECK_REL(r ? r->whole.rotation_speed_hz : NAN, z.rot_hz, TOL_ROT,
			  "no whirl (accelerometers): rotation speed");
		eng_whirlid_result_free(r);
		r = NULL;
		double ang[8], co[NCAL], cd[NCAL];
		for (int k = 0; k < 8; k++)
			ang[k] = z.angle_deg[k] * M_PI / 180.0;
		cal_table(&z, co, cd);
		eng_whirlid_contact c = {.n = g.n,
					 .time = g.t,
					 .nsensors = 8,
					 .sensor = (const double *const *)g.s,
					 .angle = ang,
					 .bit_radius = z.bit_radius,
					 .ncalibration = NCAL,
					 .cal_output = co,
					 .cal_distance = cd,
					 .rotation_speed_hz = z.rot_hz};
		eng_whirlid_contact_sensors(&c, NULL, NULL, &r, why, sizeof why);
		CHECK(r && r->whole.regime == ENG_WHIRL_NONE && r->whole.whirl_radius_m < 1e-4,
		      "no whirl (contact): regime none, radius %.3g m", r ? r->whole.whirl_radius_m : NAN);
		eng_whirlid_result_free(r);
		gen_free(&g);
	}

	check_regime_change();
	check_bad_input();
	return check_done();
}
