/* tests/engine/test_whirl_lumped.c: the lumped whirl model of sec. 5.3 against the case
 * file whirl-lumped-chapter-5.json (thesis sec. 5.3.3-5.3.4), the closed form derived
 * here from eq. 5.33-5.37, the exact linear response, and its own ODE steady states. */
#include <complex.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "whirl.h"

static const double TWO_PI = 2.0 * M_PI;

/* The case file's request (sec. 5.3.3): 1095 kg, 213124.5 N/m, zeta 0.05, Kc 1e7 N/m,
 * clearance 5 mm, bit radius 100 mm, 0.4 Hz, 1000 N, 20 s. */
static eng_whirl_lumped_params case_params(double mu, double f_hz)
{
	eng_whirl_lumped_params p = {.mass = 1095.0,
				     .stiffness = 213124.5,
				     .damping_ratio = 0.05,
				     .contact_stiffness = 1e7,
				     .clearance = 0.005,
				     .bit_radius = 0.1,
				     .friction = mu,
				     .rotation_speed = TWO_PI * f_hz,
				     .unbalance_force = 1000.0,
				     .duration = 20.0};
	return p;
}

/* The closed form derived independently: steady backward whirl in permanent contact
 * (eq. 5.33 with 5.34) gives r (K + Kc - M W^2) = Kc dr (5.35); rolling without slip
 * gives W = -R_b omega / r (5.36); eliminating r: M W^2 - (Kc dr / (R_b omega)) W -
 * (K + Kc) = 0 (5.37b), whose negative root is W; r then from eq. 5.39 as printed. */
static void closed_form_here(const eng_whirl_lumped_params *p, double *W, double *r)
{
	double M = p->mass, K = p->stiffness, Kc = p->contact_stiffness;
	double b = Kc * p->clearance / (p->bit_radius * p->rotation_speed);
	*W = (b - sqrt(b * b + 4 * M * (K + Kc))) / (2 * M);
	*r = Kc * p->clearance / (K + Kc - M * *W * *W);
}

static void test_closed_form(void)
{
	/* the case file: -6.644 Hz and 6.021 mm at 0.4 Hz, -9.757 Hz and 8.199 mm at 0.8 Hz,
	 * quoted to 4 digits: tolerance half a unit of the last digit */
	const double f[2] = {0.4, 0.8}, Wc[2] = {-6.644, -9.757}, rc[2] = {6.021e-3, 8.199e-3};
	for (int c = 0; c < 2; c++) {
		eng_whirl_lumped_params p = case_params(0.3, f[c]);
		eng_whirl_closed_form cf;
		int s = eng_whirl_closed_form_solve(&p, &cf);
		double W, r;
		closed_form_here(&p, &W, &r);
		CHECK(s == ENG_OK, "closed form at %.1f Hz: status %d", f[c], s);
		CHECK_ABS(cf.whirl_speed / TWO_PI, Wc[c], 0.0005,
			  f[c] == 0.4 ? "eq. 5.38 at 0.4 Hz vs case file (Hz)"
				      : "eq. 5.38 at 0.8 Hz vs case file (Hz)");
		CHECK_ABS(cf.whirl_radius, rc[c], 0.0005e-3,
			  f[c] == 0.4 ? "eq. 5.39 at 0.4 Hz vs case file (m)"
				      : "eq. 5.39 at 0.8 Hz vs case file (m)");
		/* the engine uses the cancellation-free form of the same root: agreement to
		 * rounding of the quadratic formula (b^2 and 4M(K+Kc) are of similar size) */
		CHECK_REL(cf.whirl_speed, W, 1e-12,
			  "eq. 5.38 equals the root of eq. 5.37b derived here");
		CHECK_REL(cf.whirl_radius, r, 1e-10,
			  "eq. 5.39 as printed equals the engine's radius");
		CHECK_REL(cf.whirl_speed * cf.whirl_radius, -p.bit_radius * p.rotation_speed, 1e-12,
			  "eq. 5.36: rolling without slip, Omega r = -R_b omega");
		CHECK(cf.in_contact &&
			      fabs(cf.contact_force - 1e7 * (cf.whirl_radius - 0.005)) < 1e-6,
		      "closed form at %.1f Hz: in contact, force Kc (r - dr) = %.0f N", f[c],
		      cf.contact_force);
		CHECK_REL(cf.omega2, sqrt((213124.5 + 1e7) / 1095.0), 1e-14,
			  "eq. 5.41: joint eigenfrequency");
	}
	/* eq. 5.40: |Omega| -> omega2 from below as omega grows; at 0.05 Hz the closed-form
	 * radius falls inside the clearance (no physical backward whirl) */
	eng_whirl_lumped_params p = case_params(0.3, 2000.0);
	eng_whirl_closed_form cf;
	eng_whirl_closed_form_solve(&p, &cf);
	CHECK(-cf.whirl_speed < cf.omega2 && -cf.whirl_speed > 0.999 * cf.omega2,
	      "eq. 5.40: at 2000 Hz |Omega| = %.4f rad/s just below omega2 = %.4f", -cf.whirl_speed,
	      cf.omega2);
	p = case_params(0.3, 0.05);
	eng_whirl_closed_form_solve(&p, &cf);
	CHECK(!cf.in_contact && cf.whirl_radius < 0.005,
	      "at 0.05 Hz the closed form is not in contact (r = %.3f mm)", cf.whirl_radius * 1e3);
	p = case_params(0.3, 0.4);
	p.clearance = 0.0;
	eng_whirl_closed_form_solve(&p, &cf);
	CHECK_REL(cf.whirl_speed, -cf.omega2, 1e-14,
		  "zero clearance: Omega = -omega2 (eq. 5.38 with dr = 0)");
}

static void test_rhs(void)
{
	/* eq. 5.31 written out here with the hard sign of eq. 5.28, at states whose slip
	 * velocity is far beyond the regularisation (tanh = +-1 to 1e-300) and in the
	 * deadband; relative agreement to rounding */
	eng_whirl_lumped_params p = case_params(0.37, 0.4);
	double C = 2 * 0.05 * sqrt(213124.5 * 1095.0), w = p.rotation_speed;
	const double st[4][4] = {{0.0061, -0.0013, 0.31, -0.07},
				 {-0.0042, 0.0049, -0.52, 0.13},
				 {0.0031, 0.0022, 0.2, -0.4},
				 {0.0, 0.0, 0.0, 0.0}};
	double worst = 0.0;
	for (int c = 0; c < 4; c++) {
		const double *y = st[c];
		double t = 1.234 + c, d[4], e[4];
		eng_whirl_lumped_rhs(&p, t, y, d);
		double r = hypot(y[0], y[1]), Ke = r > 0.005 ? 1e7 * (1 - 0.005 / r) : 0.0;
		double v = r > 0 ? (y[0] * y[3] - y[1] * y[2]) / r + 0.1 * w : 0.0;
		double S = v > 0 ? 1.0 : -1.0;
		e[0] = y[2];
		e[1] = y[3];
		e[2] = (-C * y[2] - 213124.5 * y[0] - Ke * y[0] + S * 0.37 * Ke * y[1] +
			1000 * cos(w * t)) /
		       1095;
		e[3] = (-C * y[3] - 213124.5 * y[1] - Ke * y[1] - S * 0.37 * Ke * y[0] +
			1000 * sin(w * t)) /
		       1095;
		for (int i = 0; i < 4; i++)
			worst = fmax(worst, fabs(d[i] - e[i]) / fmax(fabs(e[i]), 1e-3));
	}
	CHECK(worst < 1e-13,
	      "eq. 5.31: right-hand side matches the equations written here (rel %.1e)", worst);
}

static void test_linear_response(void)
{
	/* No contact (clearance 1 m): eq. 5.31 is linear, Z = X + iY obeys
	 * M Z'' + C Z' + K Z = F e^{i omega t} from rest: Z = A e^{i omega t} + c1 e^{s1 t} +
	 * c2 e^{s2 t}, A = F / (K - M omega^2 + i C omega), s the damped roots. Bounds: at t1
	 * (a step's end) the sum of the local errors, naccept * rtol * 2|A| (the flow is damped,
	 * errors do not grow); at the interpolated samples that plus the Hermite remainder
	 * h^4/384 max|Z''''| with h the largest step, |Z''''| <= omega^4 |A| + |s|^4 (|c1|+|c2|). */
	eng_whirl_lumped_params p = case_params(0.3, 0.4);
	p.clearance = 1.0;
	p.rtol = 1e-8;
	p.duration = 6.0;
	p.output_points = 601;
	eng_whirl_lumped_result r;
	int s = eng_whirl_lumped_run(&p, NULL, &r);
	double M = p.mass, K = p.stiffness, C = 2 * 0.05 * sqrt(K * M), w = p.rotation_speed;
	double complex A = 1000.0 / (K - M * w * w + I * C * w);
	double wn = sqrt(K / M), z = 0.05, wd = wn * sqrt(1 - z * z);
	double complex s1 = -z * wn + I * wd, s2 = -z * wn - I * wd;
	/* c1 + c2 = -A, s1 c1 + s2 c2 = -i omega A */
	double complex c2 = (-I * w * A + s1 * A) / (s2 - s1), c1 = -A - c2;
	double worst = 0.0, last = INFINITY;
	for (int k = 0; s == ENG_OK && k < r.simulation.nsamples; k++) {
		double t = r.simulation.time[k];
		double complex Z = A * cexp(I * w * t) + c1 * cexp(s1 * t) + c2 * cexp(s2 * t);
		worst = fmax(worst, cabs(r.simulation.x[k] + I * r.simulation.y[k] - Z));
		last = cabs(r.simulation.x[k] + I * r.simulation.y[k] - Z);
	}
	double bnode = r.simulation.ode.naccept * p.rtol * 2 * cabs(A);
	double h = r.simulation.ode.hbig;
	double bint = bnode +
		      pow(h, 4) / 384 * (pow(w, 4) * cabs(A) + pow(wn, 4) * (cabs(c1) + cabs(c2)));
	CHECK(s == ENG_OK && r.simulation.nsamples == 601 && r.simulation.time[600] == 6.0,
	      "no contact: 601 samples over [0, 6 s]");
	CHECK(last <= bnode,
	      "no contact: state at t1 = exact linear response (error %.2e m <= %.2e)", last,
	      bnode);
	CHECK(worst <= bint,
	      "no contact: every sample = exact linear response (max error %.2e m <= %.2e, h %.4f "
	      "s)",
	      worst, bint, h);
	eng_whirl_lumped_result_free(&r);
}

static void test_case_simulations(void)
{
	/* mu = 0.3 and 0.5 (Fig. 5.11b-d, 5.12): backward whirl at about -6.63 Hz and 6.03 mm
	 * (the thesis reads them off its plots: 0.5% tolerance), in permanent contact (Fig.
	 * 5.13), and equal to the closed form within 1%: the closed form neglects the
	 * unbalance force (assumption (ii)); F_u = 1000 N is 8.7% of the whirling force
	 * M r Omega^2 = 11.5 kN, it turns at omega - Omega relative to the orbit, so its mean
	 * effect is of second order, (0.087)^2 < 1%. */
	const double mus[2] = {0.3, 0.5};
	double Wsim[2] = {0, 0}, Rsim[2] = {0, 0};
	for (int c = 0; c < 2; c++) {
		eng_whirl_lumped_params p = case_params(mus[c], 0.4);
		eng_whirl_lumped_result r;
		double t0 = eng_now();
		int s = eng_whirl_lumped_run(&p, NULL, &r);
		double el = eng_now() - t0;
		const eng_whirl_simulation *sm = &r.simulation;
		CHECK(s == ENG_OK && sm->regime == ENG_WHIRL_BACKWARD && sm->steady,
		      "mu=%.1f: steady backward whirl (%s, %.3f s, %ld steps)", mus[c],
		      eng_whirl_regime_name(sm->regime), el, sm->ode.naccept);
		CHECK_REL(sm->whirl_speed / TWO_PI, -6.63, 0.005,
			  mus[c] == 0.3 ? "mu=0.3: whirl speed vs case file -6.63 Hz"
					: "mu=0.5: whirl speed vs case file -6.63 Hz");
		CHECK_REL(sm->whirl_radius, 6.03e-3, 0.005,
			  mus[c] == 0.3 ? "mu=0.3: whirl radius vs case file 6.03 mm"
					: "mu=0.5: whirl radius vs case file 6.03 mm");
		CHECK_REL(sm->whirl_speed, r.closed_form.whirl_speed, 0.01,
			  "ODE steady whirl speed vs closed form eq. 5.38");
		CHECK_REL(sm->whirl_radius, r.closed_form.whirl_radius, 0.01,
			  "ODE steady whirl radius vs closed form eq. 5.39");
		CHECK(sm->contact && sm->contact_fraction == 1.0 && sm->radius_min > p.clearance,
		      "mu=%.1f: always in contact in the steady state (r_min %.3f mm > 5 mm)",
		      mus[c], sm->radius_min * 1e3);
		CHECK(el < 2.0, "mu=%.1f: a 20 s simulation takes %.3f s (< 2 s)", mus[c], el);
		Wsim[c] = sm->whirl_speed;
		Rsim[c] = sm->whirl_radius;
		eng_whirl_lumped_result_free(&r);
	}
	/* sec. 5.3.4 (1): once initiated the whirl does not depend on the friction; the two
	 * runs differ only by the regularised slip (~1e-3 R_b omega) */
	CHECK_REL(Wsim[1], Wsim[0], 1e-3,
		  "backward whirl speed independent of friction (mu 0.5 vs 0.3)");
	/* the radius follows from the rolling condition r = R_b omega / |Omega| (eq. 5.36), so
	 * the same 1e-3 holds for it */
	CHECK_REL(Rsim[1], Rsim[0], 1e-3,
		  "backward whirl radius independent of friction (mu 0.5 vs 0.3)");

	/* mu = 0.1 (Fig. 5.11a): synchronous forward whirl inside the clearance, the linear
	 * steady response F_u / |K - M omega^2 + i C omega| = 4.85 mm (the start-up transient
	 * decays as e^{-zeta omega1 t}, 1e-5 by the window at 15 s) */
	eng_whirl_lumped_params p = case_params(0.1, 0.4);
	eng_whirl_lumped_result r;
	int s = eng_whirl_lumped_run(&p, NULL, &r);
	double M = p.mass, K = p.stiffness, C = 2 * 0.05 * sqrt(K * M), w = p.rotation_speed;
	double amp = 1000.0 / hypot(K - M * w * w, C * w);
	CHECK(s == ENG_OK && r.simulation.regime == ENG_WHIRL_FORWARD_SYNCHRONOUS &&
		      !r.simulation.contact,
	      "mu=0.1: forward synchronous whirl without contact (%s)",
	      eng_whirl_regime_name(r.simulation.regime));
	CHECK_ABS(r.simulation.whirl_speed / TWO_PI, 0.40, 0.001, "mu=0.1: whirl speed +0.40 Hz");
	CHECK_REL(r.simulation.whirl_radius, amp, 1e-3, "mu=0.1: radius = linear steady amplitude");
	CHECK_REL(r.simulation.whirl_radius, 4.85e-3, 0.005, "mu=0.1: radius vs case file 4.85 mm");
	eng_whirl_lumped_result_free(&r);

	/* Fig. 5.13 at 0.8 Hz, mu = 0.3: the simulation agrees with the closed form
	 * -9.757 Hz, 8.199 mm (same 1% argument, F_u/(M r Omega^2) is smaller here) */
	p = case_params(0.3, 0.8);
	s = eng_whirl_lumped_run(&p, NULL, &r);
	CHECK(s == ENG_OK && r.simulation.regime == ENG_WHIRL_BACKWARD,
	      "0.8 Hz, mu=0.3: backward whirl");
	CHECK_REL(r.simulation.whirl_speed / TWO_PI, -9.757, 0.01,
		  "0.8 Hz: simulated whirl speed vs -9.757 Hz");
	CHECK_REL(r.simulation.whirl_radius, 8.199e-3, 0.01,
		  "0.8 Hz: simulated whirl radius vs 8.199 mm");
	eng_whirl_lumped_result_free(&r);
}

static void test_sweeps(void)
{
	/* Fig. 5.11: below a critical friction synchronous forward whirl, above it backward */
	eng_whirl_lumped_params base = case_params(0.3, 0.4);
	const double mu[4] = {0.1, 0.2, 0.3, 0.5};
	eng_whirl_sweep_result r;
	int s = eng_whirl_lumped_sweep(&base, ENG_WHIRL_SWEEP_FRICTION, mu, 4, NULL, &r);
	CHECK(s == ENG_OK && r.n == 4 && r.regime[0] == ENG_WHIRL_FORWARD_SYNCHRONOUS &&
		      r.regime[1] == ENG_WHIRL_FORWARD_SYNCHRONOUS &&
		      r.regime[2] == ENG_WHIRL_BACKWARD && r.regime[3] == ENG_WHIRL_BACKWARD,
	      "friction sweep 0.1 0.2 0.3 0.5: forward synchronous, forward synchronous, backward, "
	      "backward");
	CHECK(s == ENG_OK && r.critical_index == 2,
	      "friction sweep: critical friction between 0.2 and 0.3 (index %d)",
	      s == ENG_OK ? r.critical_index : -9);
	CHECK(s == ENG_OK && fabs(r.closed_form_speed[0] - r.closed_form_speed[3]) == 0.0,
	      "closed form independent of friction");
	eng_whirl_sweep_result_free(&r);

	double mc = NAN;
	s = eng_whirl_critical_friction(&base, 0.2, 0.3, 0.002, NULL, &mc);
	CHECK(s == ENG_OK && mc > 0.2 && mc < 0.3,
	      "critical friction by bisection: %.4f in (0.2, 0.3)", mc);
	eng_whirl_lumped_params p = base;
	eng_whirl_lumped_result lr;
	p.friction = mc + 0.002;
	s = eng_whirl_lumped_run(&p, NULL, &lr);
	int above = s == ENG_OK && lr.simulation.regime == ENG_WHIRL_BACKWARD;
	eng_whirl_lumped_result_free(&lr);
	p.friction = mc - 0.002;
	s = eng_whirl_lumped_run(&p, NULL, &lr);
	/* just below the switch the start-up transient outlasts the 20 s run (regime none: the
	 * window's halves differ); well below it (mu 0.2, the sweep above) the motion settles to
	 * synchronous forward whirl. So the check here is only: not backward. */
	int below = s == ENG_OK && lr.simulation.regime != ENG_WHIRL_BACKWARD;
	eng_whirl_lumped_result_free(&lr);
	CHECK(above && below, "critical friction: backward just above it, not backward just below");
	CHECK(eng_whirl_critical_friction(&base, 0.3, 0.5, 0.01, NULL, &mc) == ENG_EINVAL,
	      "critical friction: a bracket without a switch is rejected");

	/* Fig. 5.14: whirl speed and radius against rotation speed, simulation and closed form
	 * (same 1% argument); |Omega| grows and stays below omega2 (eq. 5.40), r grows */
	const double f[3] = {0.4, 0.8, 1.6};
	double w[3];
	for (int i = 0; i < 3; i++)
		w[i] = TWO_PI * f[i];
	s = eng_whirl_lumped_sweep(&base, ENG_WHIRL_SWEEP_ROTATION_SPEED, w, 3, NULL, &r);
	int ok = s == ENG_OK, mono = ok;
	double worst = 0.0, w2 = sqrt((213124.5 + 1e7) / 1095.0);
	for (int i = 0; ok && i < 3; i++) {
		ok &= r.regime[i] == ENG_WHIRL_BACKWARD;
		worst = fmax(worst, fabs(r.whirl_speed[i] / r.closed_form_speed[i] - 1));
		worst = fmax(worst, fabs(r.whirl_radius[i] / r.closed_form_radius[i] - 1));
		mono &= -r.whirl_speed[i] < w2 &&
			(i == 0 || (r.whirl_speed[i] < r.whirl_speed[i - 1] &&
				    r.whirl_radius[i] > r.whirl_radius[i - 1]));
	}
	CHECK(ok && worst < 0.01,
	      "rotation sweep 0.4 0.8 1.6 Hz: backward, simulation = closed form (worst rel %.1e)",
	      worst);
	CHECK(mono, "rotation sweep: |Omega| and r grow with omega, |Omega| < omega2");
	eng_whirl_sweep_result_free(&r);
}

static void progress_cb(void *ctx, double f)
{
	double *a = ctx; /* a[0] last, a[1] calls, a[2] went backwards */
	if (f < a[0])
		a[2] = 1;
	a[0] = f;
	a[1] += 1;
}

static void test_api_contract(void)
{
	eng_whirl_lumped_params p = case_params(0.3, 0.4);
	eng_whirl_lumped_result r;
	p.output_points = 0;
	p.duration = 2.0;
	int s = eng_whirl_lumped_run(&p, NULL, &r);
	/* automatic output: 32 samples per period of omega2 = 96.58 rad/s over 2 s */
	int want = (int)ceil(2.0 * sqrt((213124.5 + 1e7) / 1095.0) * 32 / TWO_PI) + 1;
	CHECK(s == ENG_OK && r.simulation.nsamples == want && r.simulation.time[0] == 0.0 &&
		      r.simulation.time[want - 1] == 2.0 && r.simulation.x[0] == 0.0 &&
		      r.simulation.y[0] == 0.0,
	      "automatic output grid: %d samples from rest (want %d)", r.simulation.nsamples, want);
	eng_whirl_lumped_result_free(&r);

	double pr[3] = {0, 0, 0};
	eng_control ctl = {.progress = progress_cb, .progress_ctx = pr};
	p.duration = 3.0;
	s = eng_whirl_lumped_run(&p, &ctl, &r);
	CHECK(s == ENG_OK && pr[1] >= 2 && pr[0] == 1.0 && !pr[2],
	      "progress reported, increasing, ending at 1 (%g calls)", pr[1]);
	eng_whirl_lumped_result_free(&r);

	volatile int cancel = 1;
	eng_control cc = {.cancel = &cancel};
	s = eng_whirl_lumped_run(&p, &cc, &r);
	CHECK(s == ENG_ECANCEL && r.simulation.time == NULL,
	      "cancel flag honoured, result left empty");
	eng_control late = {.deadline = eng_now() - 1};
	CHECK(eng_whirl_lumped_run(&p, &late, &r) == ENG_ETIME, "deadline honoured");

	const struct {
		const char *what;
		size_t off;
		double v;
		int want;
	} bad[] = {
		{"mass 0", offsetof(eng_whirl_lumped_params, mass), 0.0, ENG_EINVAL},
		{"negative stiffness", offsetof(eng_whirl_lumped_params, stiffness), -1.0,
		 ENG_EINVAL},
		{"NaN friction", offsetof(eng_whirl_lumped_params, friction), NAN, ENG_EINVAL},
		{"negative clearance", offsetof(eng_whirl_lumped_params, clearance), -1e-3,
		 ENG_EINVAL},
		{"zero rotation speed", offsetof(eng_whirl_lumped_params, rotation_speed), 0.0,
		 ENG_EINVAL},
		{"infinite duration", offsetof(eng_whirl_lumped_params, duration), INFINITY,
		 ENG_EINVAL},
		{"settle fraction 1", offsetof(eng_whirl_lumped_params, settle_fraction), 1.0,
		 ENG_EINVAL},
		{"a year of simulation", offsetof(eng_whirl_lumped_params, duration), 3.15e7,
		 ENG_ERANGE},
	};
	for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
		eng_whirl_lumped_params q = case_params(0.3, 0.4);
		memcpy((char *)&q + bad[i].off, &bad[i].v, sizeof(double));
		CHECK(eng_whirl_lumped_run(&q, NULL, &r) == bad[i].want, "invalid parameters: %s",
		      bad[i].what);
	}
	eng_whirl_lumped_params q = case_params(0.3, 0.4);
	q.output_points = ENG_WHIRL_MAX_SAMPLES + 1;
	CHECK(eng_whirl_lumped_run(&q, NULL, &r) == ENG_ERANGE,
	      "too many output points: ENG_ERANGE");
	q = case_params(0.3, 0.4);
	q.unbalance_force = 0.0;
	q.duration = 2.0;
	s = eng_whirl_lumped_run(&q, NULL, &r);
	CHECK(s == ENG_OK && r.simulation.regime == ENG_WHIRL_NONE &&
		      r.simulation.whirl_radius == 0.0,
	      "no unbalance: the bit stays at the centre, regime none");
	eng_whirl_lumped_result_free(&r);
	CHECK(strcmp(eng_whirl_regime_name(ENG_WHIRL_FORWARD_SYNCHRONOUS), "forward_synchronous") ==
			      0 &&
		      strcmp(eng_whirl_regime_name(ENG_WHIRL_BACKWARD), "backward") == 0 &&
		      strcmp(eng_whirl_regime_name(ENG_WHIRL_FORWARD), "forward") == 0 &&
		      strcmp(eng_whirl_regime_name(ENG_WHIRL_NONE), "none") == 0,
	      "regime names of DESIGN 5.4");
}

static void test_from_mode(void)
{
	/* a first lateral mode with modal mass 876 kg and stiffness 1.37e5 N/m for the shape
	 * normalised to max |value| = 1, whose bit value is -0.8: referred to the bit
	 * displacement both divide by 0.64 (energies m q'^2/2 with u_b = -0.8 q) */
	double at[4] = {0.0, 40.0, 120.0, 80.0}, val[4] = {0.0, 1.0, -0.8, 0.3};
	eng_mode m = {.index = 1,
		      .frequency_hz = 2.0,
		      .modal_mass = 876.0,
		      .modal_stiffness = 1.37e5,
		      .npoints = 4,
		      .at_m = at,
		      .value = val};
	eng_whirl_lumped_params p = case_params(0.3, 0.4);
	int s = eng_whirl_lumped_from_mode(&m, &p);
	CHECK(s == ENG_OK && fabs(p.mass - 876.0 / 0.64) < 1e-9 &&
		      fabs(p.stiffness - 1.37e5 / 0.64) < 1e-6,
	      "drillstring hook: modal mass and stiffness referred to the bit (%.2f kg, %.1f N/m)",
	      p.mass, p.stiffness);
	val[2] = 0.0;
	CHECK(eng_whirl_lumped_from_mode(&m, &p) == ENG_EINVAL,
	      "drillstring hook: a mode with a bit node is rejected");
}

/* Feeds a circular (or spiral) orbit r(t) e^{i W t} sampled every dt on [0, T] */
static void feed_orbit(eng_whirl_window *w, double r0, double growth, double W, double T, double dt)
{
	for (double t = 0.0; t <= T + 1e-12; t += dt) {
		double r = r0 * exp(growth * t), c = cos(W * t), sn = sin(W * t);
		double rd = growth * r;
		eng_whirl_window_add(w, t, r * c, r * sn, rd * c - r * W * sn, rd * sn + r * W * c);
	}
}

static void test_window(void)
{
	/* synthetic orbits with known answers: for a circle eq. 5.42 is exactly Omega */
	const double w = TWO_PI * 0.4;
	struct {
		const char *what;
		double r0, growth, W, clearance;
		eng_whirl_regime want;
		int steady, contact;
	} c[] = {
		{"backward circle 6 mm at -41.7 rad/s", 6e-3, 0.0, -41.7, 5e-3, ENG_WHIRL_BACKWARD,
		 1, 1},
		{"synchronous circle 4.85 mm", 4.85e-3, 0.0, w, 5e-3, ENG_WHIRL_FORWARD_SYNCHRONOUS,
		 1, 0},
		{"forward circle at 3 omega", 2e-3, 0.0, 3 * w, 5e-3, ENG_WHIRL_FORWARD, 1, 0},
		{"spiral growing 2% per second", 3e-3, 0.02, -30.0, 5e-3, ENG_WHIRL_NONE, 0, 0},
		{"bit at rest", 0.0, 0.0, 0.0, 5e-3, ENG_WHIRL_NONE, 1, 0},
	};
	for (size_t i = 0; i < sizeof c / sizeof c[0]; i++) {
		eng_whirl_window win;
		eng_whirl_simulation sm;
		memset(&sm, 0, sizeof sm);
		eng_whirl_window_init(&win, 15.0, 20.0, c[i].clearance);
		feed_orbit(&win, c[i].r0, c[i].growth, c[i].W, 20.0, 1e-3);
		eng_whirl_window_classify(&win, w, 1e-9, &sm);
		int speed_ok = c[i].r0 == 0.0 || c[i].growth != 0.0 ||
			       fabs(sm.whirl_speed - c[i].W) < 1e-9;
		int radius_ok = c[i].growth != 0.0 || fabs(sm.whirl_radius - c[i].r0) < 1e-15;
		CHECK(sm.regime == c[i].want && sm.steady == c[i].steady &&
			      sm.contact == c[i].contact && speed_ok && radius_ok &&
			      sm.window_start == 15.0,
		      "steady-state window, %s: %s, steady %d, contact %d, %.6f rad/s, %.4f mm",
		      c[i].what, eng_whirl_regime_name(sm.regime), sm.steady, sm.contact,
		      sm.whirl_speed, sm.whirl_radius * 1e3);
	}
	/* a static offset (no rotation of the vector) is not whirl */
	eng_whirl_window win;
	eng_whirl_simulation sm;
	eng_whirl_window_init(&win, 1.0, 2.0, 5e-3);
	for (int k = 0; k <= 2000; k++)
		eng_whirl_window_add(&win, k * 1e-3, 1e-3, 2e-3, 0.0, 0.0);
	eng_whirl_window_classify(&win, w, 1e-9, &sm);
	CHECK(sm.regime == ENG_WHIRL_NONE && sm.steady && sm.whirl_speed == 0.0,
	      "steady-state window: a static offset is no whirl");
}

int main(void)
{
	test_closed_form();
	test_rhs();
	test_linear_response();
	test_case_simulations();
	test_sweeps();
	test_api_contract();
	test_from_mode();
	test_window();
	return check_done();
}
