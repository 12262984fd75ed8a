/* tests/engine/test_whirl_kin.c: bit whirl kinematics (sec. 5.2) against closed forms,
 * the thesis' examples (Fig. 5.3-5.6, eq. 5.9-5.20) and finite differences of the paths. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "whirl.h"

static const double TWO_PI = 2.0 * M_PI;

static int run_kin(eng_whirl_kin_params *p, eng_whirl_kin_result *r)
{
	return eng_whirl_kinematics(p, NULL, r);
}

static void test_paths_closed_form(void)
{
	/* eq. 5.1 written out here, and eq. 5.8 (the polar radius) as an independent identity
	 * of the same path; rounding of a few ulps of 0.12 m only */
	eng_whirl_cutter c[3] = {{0.115, 0.0}, {0.080, 1.234}, {0.040, -2.468}};
	eng_whirl_kin_params p = {.motion = {TWO_PI * 1.0, TWO_PI * -4.0, 0.005},
				  .bit_radius = 0.1,
				  .ncutters = 3,
				  .cutters = c,
				  .duration = 1.37,
				  .npoints = 1001};
	eng_whirl_kin_result r;
	int s = run_kin(&p, &r);
	CHECK(s == ENG_OK && r.npaths == 3 && r.npoints == 1001,
	      "kinematics: 3 paths of 1001 points");
	if (s != ENG_OK)
		return;
	double e1 = 0.0, e8 = 0.0;
	for (int i = 0; i < 3; i++) {
		const eng_whirl_path *q = &r.paths[i];
		for (int k = 0; k < r.npoints; k++) {
			double t = r.time[k], W = p.motion.whirl_speed, w = p.motion.rotation_speed;
			double x = 0.005 * cos(W * t) + c[i].radius * cos(c[i].phase + w * t);
			double y = 0.005 * sin(W * t) + c[i].radius * sin(c[i].phase + w * t);
			e1 = fmax(e1, fmax(fabs(q->x[k] - x), fabs(q->y[k] - y)));
			double R = sqrt(0.005 * 0.005 + c[i].radius * c[i].radius +
					2 * 0.005 * c[i].radius *
						cos((W / w - 1) * w * t - c[i].phase));
			e8 = fmax(e8, fabs(hypot(q->x[k], q->y[k]) - R));
		}
	}
	CHECK(e1 <= 1e-15, "eq. 5.1: paths match the closed form (max error %.1e m)", e1);
	CHECK(e8 <= 1e-15, "eq. 5.8: polar radius of the paths (max error %.1e m)", e8);
	CHECK(r.time[0] == 0.0 && r.time[1000] == 1.37, "time grid spans [0, duration]");
	CHECK(fabs(r.paths[1].radius_min - 0.075) < 1e-15 &&
		      fabs(r.paths[1].radius_max - 0.085) < 1e-15,
	      "eq. 5.8: radius bounds |dR - rc| and dR + rc");
	eng_whirl_kin_result_free(&r);

	/* synchronous forward whirl: Z = e^{i w t} (dR + rc e^{i theta}), a circle of radius
	 * |dR + rc e^{i theta}|; no whirl radius: a circle of radius rc */
	eng_whirl_cutter c1 = {0.0937, 0.6};
	eng_whirl_kin_params ps = {.motion = {3.1, 3.1, 0.0042},
				   .ncutters = 1,
				   .cutters = &c1,
				   .duration = 2.0,
				   .npoints = 257};
	s = run_kin(&ps, &r);
	double want = hypot(0.0042 + 0.0937 * cos(0.6), 0.0937 * sin(0.6)), dev = 0.0;
	for (int k = 0; s == ENG_OK && k < r.npoints; k++)
		dev = fmax(dev, fabs(hypot(r.paths[0].x[k], r.paths[0].y[k]) - want));
	CHECK(s == ENG_OK && dev < 1e-15,
	      "synchronous forward whirl: cutter on a circle (dev %.1e)", dev);
	CHECK(s == ENG_OK && r.hole_lobes == 0.0 && r.bending_frequency == 0.0,
	      "synchronous forward whirl: no lobes, no bending stress frequency (sec. 5.2.5)");
	eng_whirl_kin_result_free(&r);
}

/* Local maxima of the polar radius over one revolution of the bit (periodic samples). */
static int count_lobes(const eng_whirl_path *q, int n)
{
	int count = 0;
	for (int k = 0; k < n; k++) {
		double a = hypot(q->x[(k + n - 1) % n], q->y[(k + n - 1) % n]);
		double b = hypot(q->x[k], q->y[k]);
		double c = hypot(q->x[(k + 1) % n], q->y[(k + 1) % n]);
		count += b > a && b >= c;
	}
	return count;
}

static void test_hole_lobes(void)
{
	/* Fig. 5.3 (omega = 1 Hz, Omega = 4 Hz): 3 lobes; Fig. 5.4 (Omega = -4 Hz): 5 lobes;
	 * eq. 5.10 with Z = 4 and n = +1, -1 gives the same |nZ - 1|. Counted independently as
	 * the maxima of the cutter's distance to the hole centre over one bit revolution. */
	const double ratios[3] = {4.0, -4.0, -7.0};
	const int want[3] = {3, 5, 8};
	for (int c = 0; c < 3; c++) {
		eng_whirl_cutter cut = {0.115, 0.3};
		int n = 720; /* one revolution sampled without its end point (periodic) */
		eng_whirl_kin_params p = {.motion = {TWO_PI, TWO_PI * ratios[c], 0.005},
					  .ncutters = 1,
					  .cutters = &cut,
					  .duration = (double)(n - 1) / n, /* t = k/n */
					  .npoints = n};
		eng_whirl_kin_result r;
		int s = run_kin(&p, &r);
		CHECK(s == ENG_OK && fabs(r.hole_lobes - want[c]) < 1e-12 && r.hole_lobes_integer,
		      "eq. 5.9: Omega/omega = %g gives %g hole lobes (want %d)", ratios[c],
		      r.hole_lobes, want[c]);
		int counted = s == ENG_OK ? count_lobes(&r.paths[0], n) : -1;
		CHECK(counted == want[c],
		      "Omega/omega = %g: %d maxima of the path's radius per revolution (want %d)",
		      ratios[c], counted, want[c]);
		eng_whirl_kin_result_free(&r);
	}
	CHECK(fabs(eng_whirl_hole_lobes(TWO_PI * 4, TWO_PI) - abs(1 * 4 - 1)) < 1e-12 &&
		      fabs(eng_whirl_hole_lobes(-TWO_PI * 4, TWO_PI) - abs(-1 * 4 - 1)) < 1e-12 &&
		      fabs(eng_whirl_hole_lobes(TWO_PI * 8, TWO_PI) - abs(2 * 4 - 1)) < 1e-12,
	      "eq. 5.10: N = |nZ - 1| for Z = 4, n = 1, -1, 2");
	eng_whirl_cutter cut = {0.1, 0.0};
	eng_whirl_kin_params p = {.motion = {2.0, -5.0, 0.003},
				  .ncutters = 1,
				  .cutters = &cut,
				  .duration = 1.0,
				  .npoints = 11};
	eng_whirl_kin_result r;
	run_kin(&p, &r);
	CHECK(fabs(r.hole_lobes - 3.5) < 1e-12 && !r.hole_lobes_integer,
	      "Omega/omega = -2.5: 3.5 lobes, not a closed pattern");
	eng_whirl_kin_result_free(&r);
}

static void test_overlap(void)
{
	/* Fig. 5.5: Omega/omega = -4 = -1 * 4 with Z = 4 cutters on one radius: the paths
	 * overlap (eq. 5.7), each cutter follows the one ahead of it by alpha = pi/2 (eq.
	 * 5.6b with n = -1); checked on the samples: B(t0 + t1) = A(t0) with t1 = alpha/omega
	 * = 0.25 s = 50 samples (eq. 5.5). */
	eng_whirl_cutter c[4] = {
		{0.08, 0.0}, {0.08, -M_PI / 2}, {0.08, -M_PI}, {0.08, -1.5 * M_PI}};
	eng_whirl_kin_params p = {.motion = {TWO_PI, -4 * TWO_PI, 0.005},
				  .blades = 4,
				  .ncutters = 4,
				  .cutters = c,
				  .duration = 2.0,
				  .npoints = 401};
	eng_whirl_kin_result r;
	int s = run_kin(&p, &r);
	CHECK(s == ENG_OK && r.overlap && r.overlap_n == -1,
	      "eq. 5.7: Omega/omega = -4 with Z = 4 overlaps, n = -1");
	double dev = 0.0;
	for (int k = 0; s == ENG_OK && k + 50 < r.npoints; k++)
		dev = fmax(dev, hypot(r.paths[1].x[k + 50] - r.paths[0].x[k],
				      r.paths[1].y[k + 50] - r.paths[0].y[k]));
	CHECK(dev < 1e-15, "eq. 5.5: cutter B retraces cutter A's path 0.25 s later (dev %.1e m)",
	      dev);
	CHECK(s == ENG_OK && r.paths[0].follows == -1 && r.paths[1].follows == 0 &&
		      r.paths[2].follows == 0 && r.paths[3].follows == 0,
	      "eq. 5.6b: cutters 1-3 follow cutter 0");
	CHECK(fabs(eng_whirl_overlap_phase(-1, -4 * TWO_PI, TWO_PI) - M_PI / 2) < 1e-15,
	      "eq. 5.6b: alpha = 2 pi n omega / Omega = pi/2");
	eng_whirl_kin_result_free(&r);

	/* Omega/omega = -3: not a multiple of Z = 4, the paths do not coincide */
	p.motion.whirl_speed = -3 * TWO_PI;
	s = run_kin(&p, &r);
	dev = 0.0;
	for (int k = 0; s == ENG_OK && k + 50 < r.npoints; k++)
		dev = fmax(dev, hypot(r.paths[1].x[k + 50] - r.paths[0].x[k],
				      r.paths[1].y[k + 50] - r.paths[0].y[k]));
	CHECK(s == ENG_OK && !r.overlap && r.overlap_n == 0 && r.paths[1].follows == -1 &&
		      dev > 1e-3,
	      "Omega/omega = -3 with Z = 4: no overlap (paths %.1f mm apart)", dev * 1e3);
	eng_whirl_kin_result_free(&r);
	int n;
	CHECK(eng_whirl_overlap(8 * TWO_PI, TWO_PI, 4, &n) && n == 2 &&
		      !eng_whirl_overlap(4.5 * TWO_PI, TWO_PI, 4, &n) &&
		      !eng_whirl_overlap(0.0, TWO_PI, 4, &n),
	      "eq. 5.7: Omega/omega = 8 is n = 2; 4.5 and 0 are not overlaps");
}

static void test_rolling(void)
{
	/* Sliding velocity, independently: the bit's material point at the contact (radius
	 * R_b from the bit centre, towards the wall, at angle Omega t) moves by eq. 5.21 with
	 * theta_c = (Omega - omega) t; its speed is the slip on a rigid wall, |omega R_b (1-k)|. */
	const double Rb = 0.1079, dR = 0.0061, w = 2.2;
	const double speeds[5] = {-Rb * w / dR, -0.37 * Rb * w / dR, 0.0, w, Rb * w / dR};
	const double kwant[5] = {1.0, 0.37, 0.0, -dR / Rb, -1.0};
	for (int c = 0; c < 5; c++) {
		eng_whirl_motion m = {w, speeds[c], dR};
		double k = eng_whirl_rolling_factor(&m, Rb);
		double v = eng_whirl_sliding_velocity(w, Rb, k);
		double t = 0.7531, s[6];
		eng_whirl_cutter_state(&m, Rb, (speeds[c] - w) * t, t, s);
		double vc = hypot(s[2], s[3]);
		CHECK(fabs(k - kwant[c]) < 1e-12 && fabs(v - vc) < 1e-12,
		      "eq. 5.14-5.17: Omega = %.3f rad/s: k = %.4f (want %.4f), slip %.5f m/s = "
		      "contact point speed %.5f",
		      speeds[c], k, kwant[c], v, vc);
	}
	/* special values named by the thesis: pure rolling (eq. 5.11), k = 0 (5.18), k = -1
	 * (5.19), synchronous forward V = omega R_h (5.20) */
	eng_whirl_motion roll = {w, eng_whirl_no_slip_speed(w, Rb, dR), dR};
	CHECK(fabs(eng_whirl_sliding_velocity(w, Rb, eng_whirl_rolling_factor(&roll, Rb))) <
			      1e-15 &&
		      fabs(dR * roll.whirl_speed + Rb * w) < 1e-15,
	      "eq. 5.11-5.12: rolling without slip, (R_h - R_b) Omega + R_b omega = 0, no sliding");
	CHECK(fabs(eng_whirl_sliding_velocity(w, Rb, 0.0) - w * Rb) < 1e-15 &&
		      fabs(eng_whirl_sliding_velocity(w, Rb, -1.0) - 2 * w * Rb) < 1e-15,
	      "eq. 5.18-5.19: V_fmin = omega R_b, V_fmax = 2 omega R_b");
	eng_whirl_motion sync = {w, w, dR};
	CHECK(fabs(eng_whirl_sliding_velocity(w, Rb, eng_whirl_rolling_factor(&sync, Rb)) -
		   w * (Rb + dR)) < 1e-15,
	      "eq. 5.20: synchronous forward whirl slides at omega R_h");
	CHECK(isnan(eng_whirl_rolling_factor(&sync, 0.0)) &&
		      isnan(eng_whirl_no_slip_speed(w, Rb, 0.0)),
	      "rolling factor without a bit radius, no-slip speed without a whirl radius: NAN");
}

static void test_finite_differences(void)
{
	/* eq. 5.21-5.22 against central differences of the sampled path (eq. 5.1). Bounds:
	 * velocity dt^2/6 max|x'''| + 2 eps |x|/dt, acceleration dt^2/12 max|x''''| +
	 * 4 eps |x|/dt^2 (truncation plus rounding), max|x^(n)| <= dR |Omega|^n + rc omega^n. */
	eng_whirl_cutter c[2] = {{0.115, 0.4}, {0.04, 2.9}};
	double w = TWO_PI, W = -4 * TWO_PI, dR = 0.005, dt = 1e-4;
	eng_whirl_kin_params p = {.motion = {w, W, dR},
				  .ncutters = 2,
				  .cutters = c,
				  .duration = 1000 * dt,
				  .npoints = 1001};
	eng_whirl_kin_result r;
	int s = run_kin(&p, &r);
	for (int i = 0; s == ENG_OK && i < 2; i++) {
		const eng_whirl_path *q = &r.paths[i];
		double rc = c[i].radius, X = dR + rc, eps = 1e-15; /* a few ulps per sample */
		double bv =
			dt * dt / 6 * (dR * pow(fabs(W), 3) + rc * pow(w, 3)) + 2 * eps * X / dt;
		double ba =
			dt * dt / 12 * (dR * pow(W, 4) + rc * pow(w, 4)) + 4 * eps * X / (dt * dt);
		double ev = 0.0, ea = 0.0, em = 0.0;
		for (int k = 1; k + 1 < r.npoints; k++) {
			double vx = (q->x[k + 1] - q->x[k - 1]) / (2 * dt),
			       vy = (q->y[k + 1] - q->y[k - 1]) / (2 * dt);
			double ax = (q->x[k + 1] - 2 * q->x[k] + q->x[k - 1]) / (dt * dt);
			double ay = (q->y[k + 1] - 2 * q->y[k] + q->y[k - 1]) / (dt * dt);
			ev = fmax(ev, fmax(fabs(vx - q->vx[k]), fabs(vy - q->vy[k])));
			ea = fmax(ea, fmax(fabs(ax - q->ax[k]), fabs(ay - q->ay[k])));
			em = fmax(em, fabs(q->speed[k] - hypot(q->vx[k], q->vy[k])) +
					      fabs(q->accel[k] - hypot(q->ax[k], q->ay[k])));
		}
		CHECK(ev <= bv,
		      "eq. 5.21: cutter %d velocity vs central differences: %.2e <= %.2e m/s", i,
		      ev, bv);
		CHECK(ea <= ba,
		      "eq. 5.22: cutter %d acceleration vs second differences: %.2e <= %.2e m/s2",
		      i, ea, ba);
		CHECK(em == 0.0, "eq. 5.21-5.22: cutter %d magnitudes v and a", i);
	}
	eng_whirl_kin_result_free(&r);
}

static void test_errors(void)
{
	eng_whirl_cutter c = {0.1, 0.0}, bad = {NAN, 0.0};
	eng_whirl_kin_params base = {.motion = {1.0, -3.0, 0.005},
				     .ncutters = 1,
				     .cutters = &c,
				     .duration = 1.0,
				     .npoints = 11};
	eng_whirl_kin_result r;
	eng_whirl_kin_params p = base;
	p.motion.rotation_speed = 0.0;
	CHECK(run_kin(&p, &r) == ENG_EINVAL && r.paths == NULL, "zero rotation speed rejected");
	p = base;
	p.motion.whirl_radius = -1e-3;
	CHECK(run_kin(&p, &r) == ENG_EINVAL, "negative whirl radius rejected");
	p = base;
	p.cutters = &bad;
	CHECK(run_kin(&p, &r) == ENG_EINVAL, "NaN cutter radius rejected");
	p = base;
	p.ncutters = 0;
	CHECK(run_kin(&p, &r) == ENG_EINVAL, "no cutters rejected");
	p = base;
	p.npoints = ENG_WHIRL_MAX_POINTS + 1;
	CHECK(run_kin(&p, &r) == ENG_ERANGE, "too many points: ENG_ERANGE");
	eng_whirl_cutter many[ENG_WHIRL_MAX_CUTTERS];
	for (int i = 0; i < ENG_WHIRL_MAX_CUTTERS; i++)
		many[i] = c;
	p = base;
	p.cutters = many;
	p.ncutters = ENG_WHIRL_MAX_CUTTERS;
	p.npoints = (int)(ENG_WHIRL_MAX_PATH_SAMPLES / ENG_WHIRL_MAX_CUTTERS) + 1;
	CHECK(run_kin(&p, &r) == ENG_ERANGE, "too many cutters x points: ENG_ERANGE");
	p = base;
	p.duration = INFINITY;
	CHECK(run_kin(&p, &r) == ENG_EINVAL, "infinite duration rejected");
	volatile int cancel = 1;
	eng_control ctl = {.cancel = &cancel};
	CHECK(eng_whirl_kinematics(&base, &ctl, &r) == ENG_ECANCEL && r.paths == NULL,
	      "cancel flag honoured, result left empty");
	eng_whirl_kin_result_free(&r);
}

int main(void)
{
	test_paths_closed_form();
	test_hole_lobes();
	test_overlap();
	test_rolling();
	test_finite_differences();
	test_errors();
	return check_done();
}
