/* engine/stickslip.c: the torsional stick-slip simulation, its static analytics and its
 * linearised stability (stickslip.h).
 *
 * Transport (method of characteristics): every section of travel time tau_i = L_i / c_i gets
 * n_i cells of the same travel time dt (n_i = round(tau_i / dt), c_i rescaled to L_i/(n_i dt)
 * with the impedance Z_i kept; the rounding is the error the tolerance bounds). A cell then
 * carries alpha and beta unchanged from one end to the other in exactly one step. The
 * distributed sources (damping c_t, friction mu N r) are lumped at the nodes, half a cell from
 * each side, their midpoint values (O(dx^2)). A node k between the cells of impedance Z_a
 * (above) and Z_b (below) receives alpha_in from above and beta_in from below; with
 * tau_above = alpha_in + Z_a omega and tau_below = beta_in - Z_b omega, its balance
 *   J omega' = beta_in - alpha_in - (Z_a + Z_b + C) omega + F + T_ext
 * is algebraic on a massless node (solved exactly, F set-valued: stick while |beta - alpha|
 * fits within static friction, no speed threshold) and integrated by the trapezoidal rule
 * on a node with inertia (top drive, bit, mass components; the friction impulse is implicit,
 * trapezoidal while the node slides on). It then emits alpha_out = beta_in - 2 Z_b omega down
 * and beta_out = alpha_in + 2 Z_a omega up.
 * Upwind baseline (Aarsnes & Shor 2018): the same nodes, but each cell's invariant is the
 * first-order upwind blend (1 - nu) old + nu emitted with the Courant number nu = c dt/dx < 1.
 *
 * Top drive: J_td omega' = kp (Omega_sp - omega) + ki int(Omega_sp - omega) + tau(0), Omega_sp
 * = Omega (1 - e^{-t/ramp}); soft torque (Kyllingstad & Nessjoen, "A new stick-slip prevention
 * system", SPE/IADC 119660, 2009): kp = Z of the top section and ki = J_td omega_1^2, so the
 * drive's impedance J_td s + kp + ki/s is the real Z at s = i omega_1: a torsional wave of the
 * first stick-slip mode is absorbed instead of reflected (reflection (Z - Z_td)/(Z + Z_td) = 0). */
#include "stickslip.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bar.h"

#define OSC_SEVERITY  0.05 /* severity above which a non-sticking run is an oscillation: 5 % */
#define CHECK_EVERY   4096 /* steps between cancel/deadline checks and progress reports */
#define STATIC_H      1.0  /* m, the largest quadrature interval of the static analytics */
#define NEWTON_MAX    60   /* Newton iterations of a scalar or complex root */
#define SCAN_PER_MODE 64   /* scan points per half mode spacing pi/tau of the undamped roots */
#define CONT_STEPS    40   /* continuation steps of the damping scale 0 -> 1 */
#define CRIT_GRID     48   /* log-spaced speeds scanned for the critical speed */
#define CRIT_BISECT   50   /* bisections of the critical speed */

typedef struct {
	double L, x0, G, rho, J, GJ, Z, c, ct, r, w;
} sec_prop;

typedef struct {
	int ns;
	sec_prop *sp;
	int ncomp;
	double *comp_at, *comp_J; /* mass components: position, inertia */
	double tau;		  /* travel time of the string */
	double Jb, Cb;		  /* bit inertia and damper to ground */
	double omega1;		  /* first natural angular frequency, top fixed, undamped */
} string_t;

static void string_free(string_t *s)
{
	if (s) {
		free(s->sp);
		free(s->comp_at);
		free(s->comp_J);
	}
}

/* ---- the characteristic function (stability, first mode) ----------------------------- */
typedef struct {
	const string_t *st;
	int top_fixed;
	double Jtd, kp, ki;
	int bitlaw;   /* 0 none, 1 damper cb, 2 RGD delay */
	double cb;    /* Stribeck slope */
	double K, t0; /* RGD: B(s) = -K (1 - e^{-s t0}) */
	eng_cplx lam; /* damping scale: 0 undamped, 1 the model; complex on a detour path */
} charf;

static void transfer(const sec_prop *p, double len, eng_cplx lam, eng_cplx s, eng_cplx *th, eng_cplx *ta)
{
	eng_cplx g2 = (p->rho * p->J * s * s + lam * p->ct * s) / p->GJ, g = csqrt(g2), z = g * len;
	eng_cplx ch, shg, gsh; /* cosh z, sinh(z)/g, g sinh z */
	if (cabs(z) < 1e-4) {
		ch = 1 + z * z / 2;
		shg = len * (1 + z * z / 6);
		gsh = g2 * len * (1 + z * z / 6);
	} else {
		eng_cplx sh = csinh(z);
		ch = ccosh(z);
		shg = sh / g;
		gsh = g * sh;
	}
	eng_cplx t1 = ch * *th + shg / p->GJ * *ta;
	eng_cplx t2 = p->GJ * gsh * *th + ch * *ta;
	*th = t1;
	*ta = t2;
}

static eng_cplx char_F(const charf *c, eng_cplx s)
{
	const string_t *st = c->st;
	eng_cplx th = 1, ta = c->Jtd * s * s + c->lam * c->kp * s + c->ki;
	if (c->top_fixed) {
		th = 0;
		ta = 1;
	}
	int ic = 0;
	for (int i = 0; i < st->ns; i++) {
		const sec_prop *p = &st->sp[i];
		double x = p->x0, end = p->x0 + p->L;
		while (ic < st->ncomp && st->comp_at[ic] <= end) {
			double y = fmax(st->comp_at[ic], x);
			transfer(p, y - x, c->lam, s, &th, &ta);
			ta += st->comp_J[ic] * s * s * th; /* tau_below = tau_above + J s^2 theta */
			x = y;
			ic++;
		}
		transfer(p, end - x, c->lam, s, &th, &ta);
	}
	eng_cplx B = c->lam * st->Cb * s;
	if (c->bitlaw == 1)
		B += c->lam * c->cb * s;
	else if (c->bitlaw == 2)
		B += -c->lam * c->K * (1 - cexp(-s * c->t0));
	return ta + (st->Jb * s * s + B) * th;
}

/* undamped roots omega > 0 of F(i omega) (real there), the first n of them */
static int undamped_roots(const charf *c0, int n, double *w)
{
	charf c = *c0;
	c.lam = 0;
	double h = M_PI / c.st->tau / SCAN_PER_MODE, x = h * 1e-3;
	double fx = creal(char_F(&c, I * x));
	int k = 0;
	for (long it = 0; k < n && it < (long)SCAN_PER_MODE * 4 * (n + 8); it++) {
		double y = x + h, fy = creal(char_F(&c, I * y));
		if ((fx < 0) != (fy < 0)) {
			double a = x, b = y, fa = fx;
			for (int j = 0; j < 100 && b - a > 1e-15 * b; j++) {
				double mm = 0.5 * (a + b), fm = creal(char_F(&c, I * mm));
				if ((fm < 0) == (fa < 0)) {
					a = mm;
					fa = fm;
				} else
					b = mm;
			}
			w[k++] = 0.5 * (a + b);
		}
		x = y;
		fx = fy;
	}
	return k;
}

static int newton_c(const charf *c, eng_cplx *s)
{
	eng_cplx z = *s;
	int st = ENG_EMAXITER;
	for (int it = 0; it < NEWTON_MAX; it++) {
		double h = 1e-7 * fmax(cabs(z), 1e-6);
		eng_cplx f = char_F(c, z), d = (char_F(c, z + h) - char_F(c, z - h)) / (2 * h);
		if (d == 0 || !isfinite(creal(d)) || !isfinite(cimag(d)))
			break;
		eng_cplx dz = f / d;
		z -= dz;
		if (cabs(dz) <= 1e-13 * cabs(z)) {
			*s = z;
			st = ENG_OK;
			break;
		}
	}
	return st;
}

#define REAL_ROOT 1e-8 /* |Im s| <= REAL_ROOT |s|: a real (overdamped) root, its Im noise */

/* the root at damping scale 0 -> 1 from z on lam(t) = t + i b t (1 - t): 1 and *z, or 0 */
static int continue_path(const charf *c0, double b, eng_cplx *z)
{
	charf c = *c0;
	double t = 0, step = 1.0 / CONT_STEPS;
	while (t < 1 && step >= 1e-6) {
		double nt = fmin(1, t + step);
		eng_cplx zz = *z;
		c.lam = nt + I * b * nt * (1 - nt);
		if (newton_c(&c, &zz) == ENG_OK && cabs(zz - *z) < 0.25 * M_PI / c0->st->tau) {
			*z = zz;
			t = nt;
		} else
			step /= 2;
	}
	return t >= 1;
}

/* One undamped root i w0 followed to full damping: the number of distinct end points (0..2) in
 * out[]. The damping scale runs 0 -> 1 on the real path first; a root that runs off to
 * Re s = -inf on the way (an end of exactly the matching impedance) is followed round that
 * point on detours b != 0 (F is analytic in lam). The two sides of such a point can lead to two
 * different roots (the mode passes to the neighbouring frequency): both are kept, so that
 * neither is lost. */
static int continue_root(const charf *c0, double w0, eng_cplx *out)
{
	static const double detour[] = {0.5, -0.5, 1.5, -1.5};
	int n = 0;
	eng_cplx z = I * w0;
	if (continue_path(c0, 0, &z))
		out[n++] = z;
	for (int d = 0; n < 2 && d < (int)(sizeof detour / sizeof *detour); d += 2) {
		eng_cplx a = I * w0, b = I * w0;
		int ka = continue_path(c0, detour[d], &a), kb = continue_path(c0, detour[d + 1], &b);
		if (ka && n < 2 && (n == 0 || cabs(a - out[0]) > 1e-8 * cabs(a)))
			out[n++] = a;
		if (kb && n < 2 && (n == 0 || cabs(b - out[0]) > 1e-8 * cabs(b)))
			out[n++] = b;
	}
	return n;
}

#define REAL_ROOT 1e-8 /* |Im s| <= REAL_ROOT |s|: a real (overdamped) root, its Im noise */

/* The n lowest oscillatory modes at full damping (Im s > 0, ascending frequency) among the end
 * points of the continuation from the lowest n + ENG_SS_MAX_OVERDAMPED undamped roots; a root on
 * the real axis goes to over[] (*nover of them, at most ENG_SS_MAX_OVERDAMPED, its Im dropped).
 * ENG_EMAXITER when a continuation fails or fewer than n modes are found. */
static int damped_roots(const charf *c0, int n, eng_cplx *s, double *over, int *nover)
{
	enum { NU = ENG_SS_MAX_MODES + ENG_SS_MAX_OVERDAMPED };
	double w[NU];
	eng_cplx found[2 * NU];
	int k = undamped_roots(c0, n + ENG_SS_MAX_OVERDAMPED, w), st = ENG_OK, nf = 0;
	*nover = 0;
	for (int j = 0; j < k && !st; j++) {
		eng_cplx e[2];
		int ne = continue_root(c0, w[j], e);
		if (ne == 0)
			st = ENG_EMAXITER;
		for (int i = 0; i < ne; i++) {
			eng_cplx z = e[i];
			int dup = 0;
			if (fabs(cimag(z)) <= REAL_ROOT * cabs(z))
				z = creal(z);
			else
				z = creal(z) + I * fabs(cimag(z));
			for (int q = 0; q < nf && !dup; q++)
				dup = cabs(found[q] - z) <= 1e-8 * cabs(z);
			if (!dup)
				found[nf++] = z;
		}
	}
	int no = 0;
	for (int q = 0; q < nf && !st; q++) {
		if (cimag(found[q]) == 0) {
			if (*nover < ENG_SS_MAX_OVERDAMPED)
				over[(*nover)++] = creal(found[q]);
			continue;
		}
		/* insertion into s[0..no) by frequency, keeping the lowest n */
		int at = no < n ? no++ : n;
		while (at > 0 && cimag(s[at - 1]) > cimag(found[q])) {
			if (at < n)
				s[at] = s[at - 1];
			at--;
		}
		if (at < n)
			s[at] = found[q];
	}
	if (!st && no < n)
		st = ENG_EMAXITER;
	return st;
}

/* ---- model setup ---------------------------------------------------------------------- */
static double omega_sp(const eng_ss_top_drive *td, double t)
{
	return td->ramp > 0 ? td->speed * -expm1(-t / td->ramp) : td->speed;
}

static int string_setup(const eng_model *m, string_t *s)
{
	int st = ENG_OK;
	memset(s, 0, sizeof *s);
	if (!m || eng_model_check(m)) {
		st = ENG_EINVAL;
		goto out;
	}
	if (m->bit.torsional.fixed || m->bit.torsional.stiffness != 0) {
		st = ENG_EUNSUPPORTED;
		goto out;
	}
	s->ns = m->nsections;
	s->sp = calloc((size_t)s->ns, sizeof *s->sp);
	s->comp_at = calloc((size_t)m->ncomponents + 1, sizeof(double));
	s->comp_J = calloc((size_t)m->ncomponents + 1, sizeof(double));
	if (!s->sp || !s->comp_at || !s->comp_J) {
		st = ENG_ENOMEM;
		goto out;
	}
	for (int i = 0; i < m->ncomponents; i++) {
		const eng_component *c = &m->components[i];
		if (c->type == ENG_COMP_SHOCK_SUB && isfinite(c->torsional_stiffness)) {
			st = ENG_EUNSUPPORTED;
			goto out;
		}
		if (c->type == ENG_COMP_MASS && c->inertia > 0) { /* insertion sort by position */
			int j = s->ncomp++;
			while (j > 0 && s->comp_at[j - 1] > c->at) {
				s->comp_at[j] = s->comp_at[j - 1];
				s->comp_J[j] = s->comp_J[j - 1];
				j--;
			}
			s->comp_at[j] = c->at;
			s->comp_J[j] = c->inertia;
		}
	}
	double x = 0;
	for (int i = 0; i < s->ns; i++) {
		const eng_section *e = &m->sections[i];
		sec_prop *p = &s->sp[i];
		double ro = e->outer_diameter / 2, ri = e->inner_diameter / 2;
		p->L = e->length;
		p->x0 = x;
		p->G = e->material.shear_modulus;
		p->rho = e->material.density;
		p->J = M_PI / 2 * (pow(ro, 4) - pow(ri, 4));
		p->GJ = p->G * p->J;
		p->c = sqrt(p->G / p->rho);
		p->Z = p->J * sqrt(p->G * p->rho);
		p->r = ro;
		p->w = eng_survey_buoyed_weight(m, e);
		s->tau += p->L / p->c;
		x += p->L;
	}
	s->Jb = m->bit.inertia + m->bit.torsional.mass;
	s->Cb = m->bit.torsional.damping;
	/* the first mode, top fixed, undamped, then the damping at it (Squire-Whitehouse) */
	charf c = {.st = s, .top_fixed = 1};
	double w1;
	if (undamped_roots(&c, 1, &w1) != 1) {
		st = ENG_EMAXITER;
		goto out;
	}
	s->omega1 = w1;
	for (int i = 0; i < s->ns; i++) {
		const eng_section *e = &m->sections[i];
		double ro = e->outer_diameter / 2, ri = e->inner_diameter / 2;
		double A = M_PI * (ro * ro - ri * ri);
		s->sp[i].ct = eng_bar_damping(m, e, w1) * s->sp[i].J / A;
	}
out:
	if (st)
		string_free(s);
	return st;
}

static void soft_gains(const string_t *s, const eng_ss_top_drive *td, double *kp, double *ki)
{
	if (td->type == ENG_SS_TD_SOFT_TORQUE) {
		*kp = s->sp[0].Z;
		*ki = td->inertia * s->omega1 * s->omega1;
	} else {
		*kp = td->kp;
		*ki = td->ki;
	}
}

static double stribeck(const eng_ss_bit *b, double u)
{
	return b->wob * b->radius *
	       (b->mu_dynamic + (b->mu_static - b->mu_dynamic) * exp(-u / b->decay_speed));
}

static double rgd_friction(const eng_ss_bit *b)
{
	return 0.5 * b->mu * b->gamma * b->radius * b->radius * b->sigma * b->contact_length;
}

/* the bit's resisting torque in steady rotation at omega > 0 */
static double bit_torque_steady(const eng_ss_bit *b, double omega)
{
	switch (b->law) {
	case ENG_SS_BIT_STRIBECK:
		return stribeck(b, omega);
	case ENG_SS_BIT_DETOURNAY:
		return 0.5 * b->epsilon * b->radius * b->radius * 2 * M_PI * b->rop / omega + rgd_friction(b);
	default:
		return 0;
	}
}

int eng_stickslip_check(const eng_model *m, const eng_stickslip_params *p, const char **field)
{
	const char *f = NULL;
	if (!m || eng_model_check(m))
		f = "model";
	else if (!p)
		f = "params";
	else if (p->survey && eng_survey_check(p->survey, NULL))
		f = "well.survey";
	else if (p->normal_force != ENG_NORMAL_GRAVITY && p->normal_force != ENG_NORMAL_SOFT_STRING)
		f = "normal_force";
	else if (!isfinite(p->mu_static) || p->mu_static < 0)
		f = "friction.static";
	else if (!isfinite(p->mu_dynamic) || p->mu_dynamic < 0 || p->mu_dynamic > p->mu_static)
		f = "friction.dynamic";
	else if (!isfinite(p->stick_band) || p->stick_band < 0)
		f = "stick_band";
	else if (!isfinite(p->top_drive.speed) || p->top_drive.speed < 0)
		f = "top_drive.rpm";
	else if (!isfinite(p->top_drive.ramp) || p->top_drive.ramp < 0)
		f = "top_drive.ramp";
	else if (!isfinite(p->top_drive.inertia) || p->top_drive.inertia < 0)
		f = "top_drive.inertia";
	else if (p->top_drive.type == ENG_SS_TD_PI &&
		 (!isfinite(p->top_drive.kp) || !isfinite(p->top_drive.ki) || !(p->top_drive.kp > 0) ||
		  p->top_drive.ki < 0))
		f = "top_drive.controller"; /* J s^2 + kp s + ki Hurwitz on the rigid string */
	else if (p->top_drive.type != ENG_SS_TD_PI && p->top_drive.type != ENG_SS_TD_STIFF &&
		 p->top_drive.type != ENG_SS_TD_SOFT_TORQUE)
		f = "top_drive.type";
	else if (!(p->duration > 0) || !isfinite(p->duration))
		f = "duration";
	else if (!(p->output_interval > 0) || !isfinite(p->output_interval))
		f = "output_interval";
	else if (!(p->tolerance > 0) || !(p->tolerance <= 0.1))
		f = "tolerance";
	else if (!(p->settle_fraction >= 0) || !(p->settle_fraction < 1))
		f = "settle_fraction";
	else if (p->scheme != ENG_SS_CHARACTERISTICS && p->scheme != ENG_SS_UPWIND)
		f = "scheme";
	else if (p->scheme == ENG_SS_UPWIND && !(p->cfl > 0 && p->cfl <= 1))
		f = "cfl";
	else if (p->initial != ENG_SS_INIT_REST && p->initial != ENG_SS_INIT_STEADY)
		f = "initial";
	else if (p->initial == ENG_SS_INIT_STEADY &&
		 (!(p->top_drive.speed > 0) || (p->top_drive.type == ENG_SS_TD_PI && !(p->top_drive.ki > 0)) ||
		  (p->top_drive.type == ENG_SS_TD_SOFT_TORQUE && !(p->top_drive.inertia > 0))))
		f = "initial"; /* no steady rotation at the setpoint */
	else if (p->initial == ENG_SS_INIT_STEADY &&
		 !(fabs(p->perturbation) <= ENG_SS_MAX_PERTURBATION))
		f = "initial_perturbation";
	else if (p->bit.law == ENG_SS_BIT_STRIBECK || p->bit.law == ENG_SS_BIT_DETOURNAY) {
		const eng_ss_bit *b = &p->bit;
		if (!isfinite(b->wob) || b->wob < 0)
			f = "bit.wob";
		else if (!(b->radius > 0) || !isfinite(b->radius))
			f = "bit.bit_radius";
		else if (b->law == ENG_SS_BIT_STRIBECK) {
			if (!isfinite(b->mu_static) || b->mu_static < 0)
				f = "bit.mu_static";
			else if (!isfinite(b->mu_dynamic) || b->mu_dynamic < 0 ||
				 b->mu_dynamic > b->mu_static)
				f = "bit.mu_dynamic";
			else if (!(b->decay_speed > 0) || !isfinite(b->decay_speed))
				f = "bit.decay_speed";
		} else {
			if (!(b->epsilon >= 0) || !isfinite(b->epsilon))
				f = "bit.epsilon";
			else if (!(b->zeta >= 0) || !isfinite(b->zeta))
				f = "bit.zeta";
			else if (!(b->sigma >= 0) || !isfinite(b->sigma))
				f = "bit.sigma";
			else if (!(b->contact_length >= 0) || !isfinite(b->contact_length))
				f = "bit.contact_length";
			else if (!(b->mu >= 0) || !isfinite(b->mu))
				f = "bit.mu";
			else if (!(b->gamma > 0) || !isfinite(b->gamma))
				f = "bit.gamma";
			else if (b->blades < 1)
				f = "bit.blades";
			else if (!(b->rop > 0) || !isfinite(b->rop))
				f = "bit.rop";
			else if (!(p->top_drive.speed > 0))
				f = "top_drive.rpm"; /* the RGD history starts from steady cutting */
			else if (b->coupled && (!(b->axial_mass > 0) || !isfinite(b->axial_mass)))
				f = "bit.axial_mass";
			else if (b->coupled && p->initial == ENG_SS_INIT_STEADY &&
				 !(b->wob > b->sigma * b->radius * b->contact_length))
				f = "initial"; /* the wear flats alone carry the WOB: no steady cut */
		}
	} else if (p->bit.law != ENG_SS_BIT_OFF_BOTTOM)
		f = "bit.mode";
	if (field)
		*field = f;
	return f ? ENG_EINVAL : ENG_OK;
}

/* ---- static analytics ----------------------------------------------------------------- */
static double bit_tension(const eng_stickslip_params *p)
{
	return p->bit.law == ENG_SS_BIT_OFF_BOTTOM ? 0 : -p->bit.wob;
}

static int statics(const eng_model *m, const string_t *s, const eng_stickslip_params *p, eng_ss_summary *o)
{
	int st = ENG_OK;
	double *x = NULL, *N = NULL, *Nr = NULL;
	double Ts = 0, twist = 0, rot = 0;
	for (int i = s->ns - 1; i >= 0; i--) {
		const sec_prop *q = &s->sp[i];
		long n = (long)ceil(q->L / STATIC_H);
		if (n < 16)
			n = 16;
		double h = q->L / (double)n;
		x = malloc(sizeof(double) * (size_t)n);
		N = malloc(sizeof(double) * (size_t)n);
		Nr = malloc(sizeof(double) * (size_t)n);
		if (!x || !N || !Nr) {
			st = ENG_ENOMEM;
			goto out;
		}
		for (long j = 0; j < n; j++)
			x[j] = q->x0 + (j + 0.5) * h;
		if ((st = eng_survey_normal_force(m, p->survey, p->normal_force, 0, (int)n, x, NULL, N)) ||
		    (st = eng_survey_normal_force(m, p->survey, p->normal_force, bit_tension(p), (int)n, x,
						  NULL, Nr)))
			goto out;
		for (long j = n - 1; j >= 0; j--) { /* midpoint rule, bottom up */
			double dq = p->mu_static * N[j] * q->r * h;
			twist += (Ts + 0.5 * dq) / q->GJ * h;
			Ts += dq;
			rot += (p->mu_dynamic * Nr[j] * q->r + q->ct * p->top_drive.speed) * h;
		}
		free(x);
		free(N);
		free(Nr);
		x = N = Nr = NULL;
	}
	o->static_friction_torque = Ts;
	o->twist_at_breakover = twist;
	o->rotating_friction_torque =
	    rot + s->Cb * p->top_drive.speed +
	    (p->top_drive.speed > 0 ? bit_torque_steady(&p->bit, p->top_drive.speed) : 0);
out:
	free(x);
	free(N);
	free(Nr);
	return st;
}

int eng_stickslip_statics(const eng_model *m, const eng_stickslip_params *p, eng_ss_summary *o)
{
	string_t s;
	int st = ENG_EINVAL;
	if (!o || eng_stickslip_check(m, p, NULL) || (st = string_setup(m, &s)))
		goto out;
	st = statics(m, &s, p, o);
	string_free(&s);
out:
	return st;
}

/* ---- the node solve -------------------------------------------------------------------- */
/* The friction law of a node: static capacity fs, dynamic capacity fd0 + the bit law's. */
typedef struct {
	double fs, fd;	       /* string (Coulomb) capacities plus any constant bit part */
	const eng_ss_bit *bit; /* Stribeck part, or NULL */
} fric;

static double fric_fd(const fric *f, double u, double *dfd)
{
	double v = f->fd, d = 0;
	if (f->bit) {
		double e = f->bit->wob * f->bit->radius * (f->bit->mu_static - f->bit->mu_dynamic) *
			   exp(-u / f->bit->decay_speed);
		v += f->bit->wob * f->bit->radius * f->bit->mu_dynamic + e;
		d = -e / f->bit->decay_speed;
	}
	if (dfd)
		*dfd = d;
	return v;
}

static double fric_fs(const fric *f)
{
	return f->fs + (f->bit ? f->bit->wob * f->bit->radius * f->bit->mu_static : 0);
}

/* A omega' = B + wt F', F' in the friction set: the new speed; *F the friction torque. */
static double node_solve(double A, double B, int stuck, const fric *f, double wt, double band, double *F)
{
	double fs = wt * fric_fs(f), aB = fabs(B), u = 0;
	if ((stuck && aB <= fs) || aB <= wt * fric_fd(f, 0, NULL)) {
		*F = -B / wt;
		goto out;
	}
	if (!f->bit) {
		u = (aB - wt * f->fd) / A;
	} else { /* A u + wt fd(u) = |B| on (0, |B|/A]: safeguarded Newton */
		double lo = 0, hi = aB / A;
		u = 0.5 * hi;
		for (int it = 0; it < NEWTON_MAX; it++) {
			double d, g = A * u + wt * fric_fd(f, u, &d) - aB;
			if (g > 0)
				hi = u;
			else
				lo = u;
			double nu = u - g / (A + wt * d);
			if (!(nu > lo && nu < hi))
				nu = 0.5 * (lo + hi);
			if (fabs(nu - u) <= 1e-15 * hi) {
				u = nu;
				break;
			}
			u = nu;
		}
	}
	if (band > 0 && u < band && aB <= fs) {
		*F = -B / wt;
		u = 0;
		goto out;
	}
	*F = -copysign(fric_fd(f, u, NULL), B);
	u = copysign(u, B);
out:
	return u;
}

/* ---- the time simulation ---------------------------------------------------------------- */
typedef struct {
	long K;		    /* cells; nodes 0..K */
	double dt, dtc, nu; /* time step, cell travel time, Courant number */
	double *a, *b, *Zc; /* per cell: alpha arriving at its bottom, beta at its top, Z */
	double *Zs, *Fs, *Fd, *Jn, *w, *Sp, *Fp; /* per node */
	double terr;
} mesh;

static void mesh_free(mesh *g)
{
	free(g->a);
	free(g->b);
	free(g->Zc);
	free(g->Zs);
	free(g->Fs);
	free(g->Fd);
	free(g->Jn);
	free(g->w);
	free(g->Sp);
	free(g->Fp);
}

static int mesh_setup(const eng_model *m, const string_t *s, const eng_stickslip_params *p, mesh *g)
{
	int st = ENG_OK;
	long *nc = NULL, M = (long)ceil(1 / p->tolerance);
	double *xm = NULL, *N = NULL;
	memset(g, 0, sizeof *g);
	nc = malloc(sizeof(long) * (size_t)s->ns);
	if (!nc) {
		st = ENG_ENOMEM;
		goto out;
	}
	for (;; M++) { /* the largest dt = tau / M meeting both error bounds */
		double dtc = s->tau / (double)M, err = 0;
		long K = 0;
		for (int i = 0; i < s->ns; i++) {
			double ti = s->sp[i].L / s->sp[i].c;
			nc[i] = lround(ti / dtc);
			if (nc[i] < 1)
				nc[i] = 1;
			err += fabs(ti - (double)nc[i] * dtc);
			K += nc[i];
		}
		if (K > ENG_SS_MAX_CELLS) {
			st = ENG_ERANGE;
			goto out;
		}
		if (err <= p->tolerance * s->tau) {
			g->K = K;
			g->dtc = dtc;
			g->terr = err / s->tau;
			break;
		}
	}
	g->nu = p->scheme == ENG_SS_UPWIND ? p->cfl : 1;
	g->dt = g->nu * g->dtc;
	size_t K = (size_t)g->K;
	g->a = calloc(K, sizeof(double));
	g->b = calloc(K, sizeof(double));
	g->Zc = calloc(K, sizeof(double));
	g->Zs = calloc(K + 1, sizeof(double));
	g->Fs = calloc(K + 1, sizeof(double));
	g->Fd = calloc(K + 1, sizeof(double));
	g->Jn = calloc(K + 1, sizeof(double));
	g->w = calloc(K + 1, sizeof(double));
	g->Sp = calloc(K + 1, sizeof(double));
	g->Fp = calloc(K + 1, sizeof(double));
	xm = malloc(sizeof(double) * 2 * K);
	N = malloc(sizeof(double) * 2 * K);
	if (!g->a || !g->b || !g->Zc || !g->Zs || !g->Fs || !g->Fd || !g->Jn || !g->w || !g->Sp || !g->Fp ||
	    !xm || !N) {
		st = ENG_ENOMEM;
		goto out;
	}
	long e = 0;
	for (int i = 0; i < s->ns; i++) {
		double dx = s->sp[i].L / (double)nc[i];
		for (long j = 0; j < nc[i]; j++, e++) {
			xm[2 * e] = s->sp[i].x0 + (j + 0.25) * dx;
			xm[2 * e + 1] = s->sp[i].x0 + (j + 0.75) * dx;
		}
	}
	if ((st = eng_survey_normal_force(m, p->survey, p->normal_force, bit_tension(p), (int)(2 * K), xm,
					  NULL, N)))
		goto out;
	e = 0;
	int ic = 0;
	for (int i = 0; i < s->ns; i++) {
		const sec_prop *q = &s->sp[i];
		double h = 0.5 * q->L / (double)nc[i];
		for (long j = 0; j < nc[i]; j++, e++) {
			g->Zc[e] = q->Z;
			for (int side = 0; side < 2; side++) {
				long k = e + side;
				double Nk = N[2 * e + side];
				g->Zs[k] += q->Z + q->ct * h;
				g->Fs[k] += p->mu_static * Nk * q->r * h;
				g->Fd[k] += p->mu_dynamic * Nk * q->r * h;
			}
		}
		/* mass components of this section onto their nearest node */
		for (; ic < s->ncomp && s->comp_at[ic] <= q->x0 + q->L; ic++) {
			long k = e - nc[i] + lround((s->comp_at[ic] - q->x0) / (2 * h));
			g->Jn[k] += s->comp_J[ic];
		}
	}
	g->Jn[K] += s->Jb;
	g->Zs[K] += s->Cb;
out:
	free(nc);
	free(xm);
	free(N);
	if (st)
		mesh_free(g);
	return st;
}

typedef struct { /* the RGD bit's history */
	long H;
	double *th, *U;
	long jd;
	double U0, V; /* axial position and speed (coupled); uncoupled U = rop t */
	double theta; /* bit angle now */
	double V0;    /* the axial speed of the steady cut before t = 0 (rop, or the steady start's) */
} rgd_state;

/* depth of cut per blade at step n (the bit angle and U of steps <= n in the history; before
 * t = 0 steady cutting at omega_set and the axial speed V0) */
static double rgd_depth(const rgd_state *r, const eng_ss_bit *b, double omega_set, long n, double dt,
			long *jd)
{
	double thn = r->th[n % r->H], Un = r->U[n % r->H], target = thn - 2 * M_PI / b->blades, Us;
	if (target < 0) { /* before t = 0: steady cutting at the setpoint and rop */
		Us = r->V0 * target / omega_set;
	} else {
		long oldest = n - r->H + 1 > 0 ? n - r->H + 1 : 0, j = *jd < oldest ? oldest : *jd;
		while (j + 1 <= n && r->th[(j + 1) % r->H] <= target)
			j++;
		while (j > oldest && r->th[j % r->H] > target)
			j--;
		double tj = r->th[j % r->H];
		if (tj > target || j + 1 > n) { /* clipped by the history cap */
			Us = r->U[j % r->H];
		} else {
			double t1 = r->th[(j + 1) % r->H], fr = t1 > tj ? (target - tj) / (t1 - tj) : 0;
			Us = r->U[j % r->H] + fr * (r->U[(j + 1) % r->H] - r->U[j % r->H]);
		}
		*jd = j;
	}
	(void)dt;
	return fmax(0, Un - Us);
}

/* upward crossings of the mean in the samples from index i0: the mean period, or 0 */
static double mean_period(const double *t, const double *y, int i0, int n, double mean, double amp)
{
	double first = 0, last = 0;
	int count = 0, armed = 0;
	if (!(amp > 1e-9 * fmax(fabs(mean), 1e-300)))
		n = 0; /* a flat signal: no period */
	for (int i = i0 + 1; i < n; i++) {
		if (y[i - 1] < mean - 0.25 * amp)
			armed = 1;
		if (armed && y[i - 1] < mean && y[i] >= mean) {
			double tc = t[i - 1] + (mean - y[i - 1]) / (y[i] - y[i - 1]) * (t[i] - t[i - 1]);
			if (count++ == 0)
				first = tc;
			last = tc;
			armed = 0;
		}
	}
	return count >= 2 ? (last - first) / (count - 1) : 0;
}

void eng_stickslip_result_free(eng_stickslip_result *r)
{
	if (r) {
		free(r->time);
		free(r->surface_speed);
		free(r->bit_speed);
		free(r->surface_torque);
		free(r->bit_torque);
		free(r);
	}
}

/* The state of one time simulation: the string, its mesh and the top drive's and bit's states. */
typedef struct {
	const eng_stickslip_params *p;
	string_t s;
	mesh g;
	rgd_state rg;
	int have_s, have_g;
	double kp, ki;	   /* the drive's gains (soft torque: tuned) */
	int top_inertial;  /* 0: the top speed is imposed (stiff) */
	double Itd, etd;   /* the PI's integral of the speed error, and the error at the last step */
	int rgd;	   /* the bit law is RGD */
	double rgd_fd;	   /* the RGD bit's torque (cutting + wear flats) at the current depth of cut */
	fric fbit;	   /* the bit node's Stribeck part (fs, fd filled per step) */
	long nsteps, nsamp;
	eng_ss_top_drive td; /* the drive's setpoint law (a steady start: no ramp) */
} sim_t;

static void sim_free(sim_t *S)
{
	if (S->have_g)
		mesh_free(&S->g);
	if (S->have_s)
		string_free(&S->s);
	free(S->rg.th);
	free(S->rg.U);
}

/* The RGD bit's torque in steady cutting at omega > 0; sets the history's axial speed (coupled:
 * the speed n d omega / (2 pi) of the depth d at which the cut carries the WOB; uncoupled: the
 * imposed rop, the depth capped by the WOB as in rgd_advance). */
static double rgd_steady(sim_t *S, double omega)
{
	const eng_ss_bit *b = &S->p->bit;
	double cap = fmax(0, b->wob - b->sigma * b->radius * b->contact_length) /
		     (b->zeta * b->epsilon * b->radius * b->blades),
	       d;
	if (b->coupled) {
		d = cap;
		S->rg.V = S->rg.V0 = b->blades * d * omega / (2 * M_PI);
	} else
		d = fmin(2 * M_PI * b->rop / (b->blades * omega), cap);
	return 0.5 * b->epsilon * b->radius * b->radius * b->blades * d + rgd_friction(b);
}

/* The steady start (eng_stickslip_params.initial): from the bit up, each node's balance at the
 * speed Omega with sliding friction F_k = -fd_k(Omega) gives the torque of the cell above it,
 * tau_{k-1} = tau_k - fd_k - C_k Omega (C_k the node's lumped damper; the bit's fd includes its
 * law); the cells' invariants are tau -+ Z w at the perturbed speed w = (1 + perturbation) Omega,
 * the PI's integral holds the drive torque -tau_{-1} (ki > 0, checked), and every inertial
 * node's trapezoidal state (Sp, Fp) is that of the initial fields. */
static void steady_init(sim_t *S)
{
	mesh *g = &S->g;
	long K = g->K;
	double W = S->td.speed, w = W * (1 + S->p->perturbation), tau = 0;
	double bit_extra = S->rgd ? rgd_steady(S, W) : 0;
	for (long k = K; k >= 0; k--) {
		double C = g->Zs[k] - (k > 0 ? g->Zc[k - 1] : 0) - (k < K ? g->Zc[k] : 0), fd;
		if (k == K) {
			fric f = S->fbit;
			f.fd = g->Fd[k] + bit_extra;
			fd = fric_fd(&f, W, NULL);
		} else
			fd = g->Fd[k];
		g->Fp[k] = -fd;
		tau = tau - fd - C * W; /* now the torque of the cell above node k */
		if (k > 0) {
			g->a[k - 1] = tau - g->Zc[k - 1] * w;
			g->b[k - 1] = tau + g->Zc[k - 1] * w;
		}
		g->w[k] = w;
	}
	S->rgd_fd = bit_extra;
	if (!S->top_inertial)
		g->w[0] = W;
	else
		S->Itd = -tau / S->ki;
	S->etd = W - g->w[0];
	for (long k = 0; k <= K; k++) {
		double known = (k < K ? g->b[k] : 0) - (k > 0 ? g->a[k - 1] : 0);
		if (k == 0)
			known += S->kp * (W - g->w[0]) + S->ki * S->Itd;
		g->Sp[k] = known - g->Zs[k] * g->w[k];
	}
}

/* The string, its mesh, the step and sample counts (capped: ENG_ERANGE), the drive's gains and
 * the RGD history buffers; the top drive's inertia joins node 0. ENG_OK or an error; sim_free
 * releases what was set up either way. */
static int sim_setup(const eng_model *m, const eng_stickslip_params *p, sim_t *S)
{
	int st = ENG_OK;
	memset(S, 0, sizeof *S);
	S->p = p;
	if ((st = string_setup(m, &S->s)))
		goto out;
	S->have_s = 1;
	if ((st = mesh_setup(m, &S->s, p, &S->g)))
		goto out;
	S->have_g = 1;
	S->nsteps = (long)ceil(p->duration / S->g.dt - 1e-9);
	S->nsamp = (long)floor(p->duration / p->output_interval + 1e-9) + 1;
	if (S->nsteps > ENG_SS_MAX_STEPS || S->nsamp > ENG_SS_MAX_SAMPLES) {
		st = ENG_ERANGE;
		goto out;
	}
	soft_gains(&S->s, &p->top_drive, &S->kp, &S->ki);
	S->rgd = p->bit.law == ENG_SS_BIT_DETOURNAY;
	if (S->rgd) {
		S->rg.H = S->nsteps + 2 < ENG_SS_MAX_HISTORY ? S->nsteps + 2 : ENG_SS_MAX_HISTORY;
		S->rg.th = calloc((size_t)S->rg.H, sizeof(double));
		S->rg.U = calloc((size_t)S->rg.H, sizeof(double));
		if (!S->rg.th || !S->rg.U) {
			st = ENG_ENOMEM;
			goto out;
		}
		S->rg.V = S->rg.V0 = p->bit.rop;
		S->rgd_fd = 0.5 * p->bit.epsilon * p->bit.radius * p->bit.radius * 2 * M_PI * p->bit.rop /
				p->top_drive.speed +
			    rgd_friction(&p->bit);
	}
	S->top_inertial = p->top_drive.type != ENG_SS_TD_STIFF;
	S->g.Jn[0] += S->top_inertial ? p->top_drive.inertia : 0;
	if (p->bit.law == ENG_SS_BIT_STRIBECK)
		S->fbit.bit = &p->bit;
	S->td = p->top_drive;
	if (p->initial == ENG_SS_INIT_STEADY) {
		S->td.ramp = 0;
		steady_init(S);
	}
out:
	return st;
}

/* A new result with room for nsamp samples, sample 0 at rest (t = 0); NULL when out of memory. */
static eng_stickslip_result *result_alloc(long nsamp)
{
	eng_stickslip_result *r = calloc(1, sizeof *r);
	if (!r)
		goto out;
	r->time = malloc(sizeof(double) * (size_t)nsamp);
	r->surface_speed = malloc(sizeof(double) * (size_t)nsamp);
	r->bit_speed = malloc(sizeof(double) * (size_t)nsamp);
	r->surface_torque = malloc(sizeof(double) * (size_t)nsamp);
	r->bit_torque = malloc(sizeof(double) * (size_t)nsamp);
	if (!r->time || !r->surface_speed || !r->bit_speed || !r->surface_torque || !r->bit_torque) {
		eng_stickslip_result_free(r);
		r = NULL;
		goto out;
	}
	r->time[0] = r->surface_speed[0] = r->bit_speed[0] = r->surface_torque[0] = r->bit_torque[0] = 0;
out:
	return r;
}

/* The new speed of node k (1 <= k, or the top of an inertial drive) receiving alpha ain from
 * above and beta bin from below, at the drive's setpoint wsp: a massless node solved exactly
 * (set-valued friction), a node with inertia (the top drive with its PI terms, the bit, mass
 * components) by the trapezoidal rule with the friction impulse implicit; updates the node's
 * trapezoidal state (Sp, Fp) and, at the top, the PI's integral. */
static double node_step(sim_t *S, long k, double ain, double bin, double wsp)
{
	mesh *g = &S->g;
	const eng_stickslip_params *p = S->p;
	long K = g->K;
	double dt = g->dt, wo = g->w[k], wn, F = 0;
	int stuck = wo == 0;
	if (g->Jn[k] == 0 && k != 0) { /* massless: exact */
		fric f = {g->Fs[k], g->Fd[k], NULL};
		if (k == K) {
			f = S->fbit;
			f.fs = g->Fs[k] + (S->rgd ? S->rgd_fd : 0);
			f.fd = g->Fd[k] + (S->rgd ? S->rgd_fd : 0);
		}
		wn = node_solve(g->Zs[k], bin - ain, stuck, &f, 1, p->stick_band, &F);
	} else { /* inertial: trapezoidal rule, A w' = B + F' */
		double Aeff = g->Zs[k], known = bin - ain, J = g->Jn[k];
		fric fb = S->fbit;
		fb.fs = g->Fs[k];
		fb.fd = g->Fd[k];
		if (k == K && S->rgd) {
			fb.fs += S->rgd_fd;
			fb.fd += S->rgd_fd;
		}
		if (k == 0) {
			Aeff += S->kp + 0.5 * S->ki * dt;
			known += S->kp * wsp + S->ki * (S->Itd + 0.5 * dt * (S->etd + wsp));
		}
		if (k != K)
			fb.bit = NULL;
		double A = J > 0 ? J / dt + 0.5 * Aeff : Aeff;
		double B = J > 0 ? J / dt * wo + 0.5 * (g->Sp[k] + known) : known;
		wn = NAN;
		if (J > 0 && !stuck) {
			wn = node_solve(A, B + 0.5 * g->Fp[k], 0, &fb, 0.5, p->stick_band, &F);
			if (wn == 0 || (wn < 0) != (wo < 0))
				wn = NAN;
		}
		if (isnan(wn))
			wn = node_solve(A, B, stuck, &fb, 1, p->stick_band, &F);
		g->Fp[k] = F;
		g->Sp[k] = known - Aeff * wn;
		if (k == 0) {
			double en = wsp - wn;
			S->Itd += 0.5 * dt * (S->etd + en);
			S->etd = en;
		}
	}
	return wn;
}

/* One time step of the transport: every node top to bottom takes its new speed and emits its
 * invariants into the cells beside it (upwind: blended with the Courant number). *Tsurf, *Tbit:
 * the torque at the top of the string and the torque it delivers to the bit, after the step. */
static void transport_step(sim_t *S, double wsp, double *Tsurf, double *Tbit)
{
	mesh *g = &S->g;
	long K = g->K;
	double nu = g->nu, aprev = 0; /* the old alpha of the cell above the node */
	for (long k = 0; k <= K; k++) {
		double ain = aprev, bin = k < K ? g->b[k] : 0, wn;
		wn = k == 0 && !S->top_inertial ? wsp : node_step(S, k, ain, bin, wsp);
		g->w[k] = wn;
		if (k > 0)
			g->b[k - 1] = (1 - nu) * g->b[k - 1] + nu * (ain + 2 * g->Zc[k - 1] * wn);
		if (k < K) {
			aprev = g->a[k];
			g->a[k] = (1 - nu) * g->a[k] + nu * (bin - 2 * g->Zc[k] * wn);
		}
		if (k == 0)
			*Tsurf = -(bin - (K > 0 ? g->Zc[0] : 0) * wn);
		if (k == K)
			*Tbit = -(ain + (K > 0 ? g->Zc[K - 1] : 0) * wn);
	}
}

/* The RGD bit after step n (the bit's speed was wb_old before it): the bit angle, the axial
 * position (coupled: M U'' = wob - W; uncoupled: the imposed rate while the bit turns), and the
 * bit torque at the new depth of cut (uncoupled: the cut capped by what the WOB can press). */
static void rgd_advance(sim_t *S, long n, double wb_old)
{
	const eng_ss_bit *bl = &S->p->bit;
	rgd_state *rg = &S->rg;
	double dt = S->g.dt, omega_set = S->p->top_drive.speed, wb = S->g.w[S->g.K], W;
	rg->theta += 0.5 * dt * (wb_old + wb);
	double Uo = rg->U[(n - 1) % rg->H], Un;
	if (bl->coupled) {
		double dn = rgd_depth(rg, bl, omega_set, n - 1, dt, &rg->jd);
		W = dn > 0 ? bl->blades * bl->zeta * bl->epsilon * bl->radius * dn +
				 bl->sigma * bl->radius * bl->contact_length
			   : 0;
		double Vn = rg->V + dt * (bl->wob - W) / bl->axial_mass;
		Un = Uo + 0.5 * dt * (rg->V + Vn);
		rg->V = Vn;
	} else /* the imposed rate of penetration, held while the bit does not turn */
		Un = Uo + (wb > 0 ? bl->rop * dt : 0);
	rg->th[n % rg->H] = rg->theta;
	rg->U[n % rg->H] = Un;
	double dn = rgd_depth(rg, bl, omega_set, n, dt, &rg->jd);
	if (!bl->coupled) /* the WOB bounds the cut: zeta eps a d + sigma a l <= W */
		dn = fmin(dn, fmax(0, bl->wob - bl->sigma * bl->radius * bl->contact_length) /
				  (bl->zeta * bl->epsilon * bl->radius * bl->blades));
	S->rgd_fd = 0.5 * bl->epsilon * bl->radius * bl->radius * bl->blades * dn + rgd_friction(bl);
}

/* Extremes and sums of the settled part of the run. */
typedef struct {
	double wmin, wmax, wsum, Tmin, Tmax;
	long nset, nstuck, i_settle;
} settle_stats;

static void settle_add(settle_stats *a, double wb, double Tsurf, double band, long isamp)
{
	if (a->i_settle < 0)
		a->i_settle = isamp;
	a->wmin = fmin(a->wmin, wb);
	a->wmax = fmax(a->wmax, wb);
	a->wsum += wb;
	a->Tmin = fmin(a->Tmin, Tsurf);
	a->Tmax = fmax(a->Tmax, Tsurf);
	a->nset++;
	a->nstuck += fabs(wb) <= band;
}

/* The dynamic part of the summary from the settled statistics and the sampled bit speed. */
static void summary_finish(eng_stickslip_result *r, const settle_stats *a)
{
	eng_ss_summary *o = &r->summary;
	double mean = a->nset ? a->wsum / (double)a->nset : 0;
	o->bit_speed_mean = mean;
	o->bit_speed_max = a->nset ? a->wmax : 0;
	o->severity = a->nset && mean != 0 ? (a->wmax - a->wmin) / (2 * fabs(mean)) : 0;
	o->surface_torque_min = a->nset ? a->Tmin : 0;
	o->surface_torque_max = a->nset ? a->Tmax : 0;
	o->stuck_fraction = a->nset ? (double)a->nstuck / (double)a->nset : 0;
	o->period = a->i_settle >= 0 ? mean_period(r->time, r->bit_speed, (int)a->i_settle, r->nsamples, mean,
						   0.5 * (a->wmax - a->wmin))
				     : 0;
	o->regime = o->stuck_fraction > 0	 ? ENG_SS_STICK_SLIP
		    : o->severity > OSC_SEVERITY ? ENG_SS_TORSIONAL_OSCILLATION
						 : ENG_SS_SMOOTH;
}

int eng_stickslip_run_alloc(const eng_model *m, const eng_stickslip_params *p, const eng_control *ctl,
			    eng_stickslip_result **out)
{
	int st = ENG_OK, have_S = 0;
	sim_t S;
	eng_stickslip_result *r = NULL;
	if (!out || eng_stickslip_check(m, p, NULL)) {
		st = ENG_EINVAL;
		goto out;
	}
	*out = NULL;
	have_S = 1;
	if ((st = sim_setup(m, p, &S)))
		goto out;
	if (!(r = result_alloc(S.nsamp))) {
		st = ENG_ENOMEM;
		goto out;
	}
	r->dt = S.g.dt;
	r->cells = S.g.K;
	r->travel_time_error = S.g.terr;
	r->first_mode_hz = S.s.omega1 / (2 * M_PI);
	r->soft_kp = S.kp;
	r->soft_ki = S.ki;
	if ((st = statics(m, &S.s, p, &r->summary)))
		goto out;
	if (p->initial == ENG_SS_INIT_STEADY) { /* sample 0: the initial state */
		long K0 = S.g.K;
		r->surface_speed[0] = S.g.w[0];
		r->bit_speed[0] = S.g.w[K0];
		r->surface_torque[0] = -(S.g.b[0] - S.g.Zc[0] * S.g.w[0]);
		r->bit_torque[0] = -(S.g.a[K0 - 1] + S.g.Zc[K0 - 1] * S.g.w[K0]);
	}
	double dt = S.g.dt, t_settle = (1 - (p->settle_fraction > 0 ? p->settle_fraction : 0.5)) * p->duration;
	settle_stats a = {INFINITY, -INFINITY, 0, INFINITY, -INFINITY, 0, 0, -1};
	long K = S.g.K, isamp = 1;
	for (long n = 1; n <= S.nsteps; n++) {
		double t = n * dt, Tsurf = 0, Tbit = 0, wb_old = S.g.w[K];
		transport_step(&S, omega_sp(&S.td, t), &Tsurf, &Tbit);
		if (S.rgd)
			rgd_advance(&S, n, wb_old);
		if (t >= t_settle - 1e-12)
			settle_add(&a, S.g.w[K], Tsurf, p->stick_band, isamp);
		while (isamp < S.nsamp && t >= isamp * p->output_interval - 0.5 * dt) {
			r->time[isamp] = t;
			r->surface_speed[isamp] = S.g.w[0];
			r->bit_speed[isamp] = S.g.w[K];
			r->surface_torque[isamp] = Tsurf;
			r->bit_torque[isamp] = Tbit;
			isamp++;
		}
		if (n % CHECK_EVERY == 0) {
			if ((st = eng_control_check(ctl)))
				goto out;
			eng_control_progress(ctl, (double)n / (double)S.nsteps);
		}
	}
	r->nsamples = (int)isamp;
	summary_finish(r, &a);
	eng_control_progress(ctl, 1);
	*out = r;
	r = NULL;
out:
	if (have_S)
		sim_free(&S);
	eng_stickslip_result_free(r);
	return st;
}

/* ---- linearised stability ---------------------------------------------------------------- */
static int charf_setup(const string_t *s, const eng_stickslip_params *p, double speed, charf *c)
{
	memset(c, 0, sizeof *c);
	c->st = s;
	c->lam = 1;
	c->top_fixed = p->top_drive.type == ENG_SS_TD_STIFF;
	c->Jtd = p->top_drive.inertia;
	eng_ss_top_drive td = p->top_drive;
	soft_gains(s, &td, &c->kp, &c->ki);
	const eng_ss_bit *b = &p->bit;
	if (b->law == ENG_SS_BIT_STRIBECK) {
		c->bitlaw = 1;
		c->cb = -b->wob * b->radius * (b->mu_static - b->mu_dynamic) * exp(-speed / b->decay_speed) /
			b->decay_speed;
	} else if (b->law == ENG_SS_BIT_DETOURNAY && !b->coupled) {
		c->bitlaw = 2;
		c->K = b->epsilon * b->radius * b->radius * b->blades * b->rop / (2 * speed);
		c->t0 = 2 * M_PI / (b->blades * speed);
		c->cb = -c->K * c->t0;
	}
	return b->law == ENG_SS_BIT_DETOURNAY && b->coupled ? ENG_EUNSUPPORTED : ENG_OK;
}

/* the nmodes oscillatory modes z at speed, the largest growth rate among them and its mode;
 * over, nover: the overdamped roots (may be NULL: not kept) */
static int growth(const string_t *s, const eng_stickslip_params *p, double speed, int nmodes, eng_cplx *z,
		  double *gmax, int *imax, double *over, int *nover)
{
	charf c;
	double o[ENG_SS_MAX_OVERDAMPED];
	int st = charf_setup(s, p, speed, &c), no = 0;
	if (st || (st = damped_roots(&c, nmodes, z, over ? over : o, nover ? nover : &no)))
		goto out;
	*gmax = -INFINITY;
	for (int j = 0; j < nmodes; j++)
		if (creal(z[j]) > *gmax) {
			*gmax = creal(z[j]);
			*imax = j + 1;
		}
out:
	return st;
}

void eng_ss_stability_free(eng_ss_stability *s)
{
	if (s) {
		free(s->s);
		free(s);
	}
}

int eng_stickslip_stability_alloc(const eng_model *m, const eng_stickslip_params *p, int nmodes,
				  double speed_max, const eng_control *ctl, eng_ss_stability **out)
{
	int st = ENG_OK, have_s = 0, im = 0;
	string_t s;
	eng_ss_stability *r = NULL;
	eng_cplx z[ENG_SS_MAX_MODES];
	double gm;
	if (!out || eng_stickslip_check(m, p, NULL) || nmodes < 1 || nmodes > ENG_SS_MAX_MODES ||
	    !(p->top_drive.speed > 0) || !isfinite(speed_max)) {
		st = ENG_EINVAL;
		goto out;
	}
	*out = NULL;
	if (p->bit.law == ENG_SS_BIT_DETOURNAY && p->bit.coupled) {
		st = ENG_EUNSUPPORTED;
		goto out;
	}
	if ((st = string_setup(m, &s)))
		goto out;
	have_s = 1;
	r = calloc(1, sizeof *r);
	if (!r || !(r->s = calloc((size_t)nmodes, sizeof(eng_cplx)))) {
		st = ENG_ENOMEM;
		goto out;
	}
	r->nmodes = nmodes;
	charf c;
	charf_setup(&s, p, p->top_drive.speed, &c);
	r->bit_slope = c.cb;
	if ((st = growth(&s, p, p->top_drive.speed, nmodes, r->s, &gm, &im, r->overdamped, &r->noverdamped)))
		goto out;
	r->critical_speed = NAN;
	if (speed_max > 0) { /* the highest speed where the largest growth rate changes sign */
		double hi = speed_max, ghi;
		int ihi = 0;
		if ((st = growth(&s, p, hi, nmodes, z, &ghi, &ihi, NULL, NULL)))
			goto out;
		if (ghi > 0) {
			r->critical_speed = INFINITY;
			r->critical_mode = ihi;
		} else {
			double lo = hi, glo = ghi;
			int ilo = ihi;
			r->critical_speed = 0;
			for (int k = 1; k <= CRIT_GRID && glo <= 0; k++) {
				hi = lo;
				lo = speed_max * pow(1e-3, (double)k / CRIT_GRID);
				if ((st = growth(&s, p, lo, nmodes, z, &glo, &ilo, NULL, NULL)))
					goto out;
				if ((st = eng_control_check(ctl)))
					goto out;
			}
			if (glo > 0) {
				for (int k = 0; k < CRIT_BISECT; k++) {
					double mid = 0.5 * (lo + hi), gmid;
					int imid = 0;
					if ((st = growth(&s, p, mid, nmodes, z, &gmid, &imid, NULL, NULL)))
						goto out;
					if (gmid > 0) {
						lo = mid;
						ilo = imid;
					} else
						hi = mid;
				}
				r->critical_speed = 0.5 * (lo + hi);
				r->critical_mode = ilo;
			}
		}
	}
	*out = r;
	r = NULL;
out:
	if (have_s)
		string_free(&s);
	eng_ss_stability_free(r);
	return st;
}
