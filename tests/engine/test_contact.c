/* tests/engine/test_contact.c: the disk-holewall contact element of sec. 6.3 (engine/contact.c):
 * force laws against their closed forms and the consistent tangents K = dg/dd, C = dg/dv
 * (eq. 6.31-6.52) against central differences at random states in and out of contact. */
#include "check.h"
#include "contact.h"

#include <math.h>
#include <string.h>

static unsigned long long rng = 0x2545F4914F6CDD1DULL;
static double urand(void) /* deterministic, in [0, 1) */
{
	rng ^= rng << 13;
	rng ^= rng >> 7;
	rng ^= rng << 17;
	return (double)(rng >> 11) / 9007199254740992.0;
}
static double srand1(double lo, double hi)
{
	return lo + (hi - lo) * urand();
}

static double dot3(const double *a, const double *b)
{
	return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void cross3(const double *a, const double *b, double *c)
{
	c[0] = a[1] * b[2] - a[2] * b[1];
	c[1] = a[2] * b[0] - a[0] * b[2];
	c[2] = a[0] * b[1] - a[1] * b[0];
}

/* A random element: tilted normal, one of the three force laws. */
static void random_element(eng_contact *c, int law)
{
	double n[3] = {srand1(-0.3, 0.3), srand1(-0.3, 0.3), 1.0}, nn = sqrt(dot3(n, n));
	for (int i = 0; i < 3; i++)
		c->n[i] = n[i] / nn;
	c->clearance = srand1(0.5e-3, 2e-3);
	c->exponent = law == 0 ? 1.0 : law == 1 ? 1.5 : 2.0 / 3.0;
	c->stiffness = srand1(1e6, 5e7) * pow(1e-3, 1.0 - c->exponent); /* ~ same force scale */
	c->damping = srand1(1e3, 1.5e5);
	c->friction = srand1(0.1, 0.7);
	c->axial_friction = srand1(0.05, 0.5);
	c->disk_radius = srand1(0.05, 0.15);
	c->rotation_speed = srand1(2.0, 20.0);
	c->epsilon = 1e-3;
}

/* The element's kinks: touching, the normal force at zero, the two regularisation bounds. A
 * central difference straddling one measures a one-sided mix, so such states are skipped. */
static int near_kink(const eng_contact *c, const eng_contact_state *s, const double v[3])
{
	double vl = fabs(dot3(v, c->n)), sw = sqrt(dot3(s->slip, s->slip));
	return fabs(s->gap) < 0.05 * c->clearance ||
	       (s->in_contact && (s->elastic_force + s->damping_force) < 0.05 * s->elastic_force) ||
	       fabs(vl - c->epsilon) < 0.05 * c->epsilon || fabs(sw - c->epsilon) < 0.05 * c->epsilon;
}

/* max |A - B| / max |A| over a 6 x 3 matrix. */
static double rel_diff(const double *A, const double *B)
{
	double num = 0, den = 0;
	for (int i = 0; i < 18; i++) {
		num = fmax(num, fabs(A[i] - B[i]));
		den = fmax(den, fabs(A[i]));
	}
	return den > 0 ? num / den : num;
}

int main(void)
{
	/* ---- force laws against eq. 6.12-6.30 evaluated by hand -------------------------- */
	{
		eng_contact c = {{0, 0, 1}, 1e-3, 5e7, 1.0, 1.5e5, 0.5, 0.3, 0.1, 2 * M_PI * 3, 1e-3};
		CHECK(eng_contact_check(&c) == ENG_OK, "a valid element passes the check");
		eng_contact bad = c;
		bad.n[2] = 0.9;
		CHECK(eng_contact_check(&bad) == ENG_EINVAL, "a non-unit normal is rejected");
		bad = c;
		bad.epsilon = 0;
		CHECK(eng_contact_check(&bad) == ENG_EINVAL, "a zero regularisation velocity is rejected");

		eng_contact_state s;
		double d[3] = {0.9e-3 * cos(0.7), 0.9e-3 * sin(0.7), 2.3e-3}, v[3] = {0.01, -0.02, 0.003};
		eng_contact_eval(&c, d, v, &s);
		int zero = 1;
		for (int i = 0; i < 6; i++)
			zero &= s.g[i] == 0.0;
		CHECK(!s.in_contact && zero, "inside the clearance: no contact and no force (eq. 6.10)");

		/* in contact at rest: elastic force only, friction from the rotation (eq. 6.19) */
		double ang = 0.7, r = 1.385e-3;
		double dd[3] = {r * cos(ang), r * sin(ang), 4.1e-3}, v0[3] = {0, 0, 0};
		eng_contact_eval(&c, dd, v0, &s);
		double fe = 5e7 * (r - 1e-3);
		CHECK(s.in_contact, "beyond the clearance: contact");
		CHECK_REL(s.normal_force, fe, 1e-12, "linear law f_e = k_e (|d_t| - dR) (eq. 6.12)");
		/* the wall pushes the disk back toward the hole axis: force on the structure -g */
		CHECK_REL(-s.g[0], -fe * cos(ang) - 0.5 * fe * (-sin(ang)), 1e-12,
			  "x force: normal plus friction opposing the rotation slip (eq. 6.14, 6.19)");
		CHECK_REL(-s.g[1], -fe * sin(ang) - 0.5 * fe * cos(ang), 1e-12,
			  "y force: normal plus friction opposing the rotation slip");
		/* moment of the friction R_d u x f_t, about the axis: -R_d mu f_e (eq. 6.24) */
		CHECK_REL(-s.g[5], -0.1 * 0.5 * fe, 1e-12, "friction moment about n (eq. 6.24)");
		CHECK_ABS(s.g[2], 0.0, 1e-9, "no axial force at zero axial velocity (eq. 6.29)");

		/* hard and soft laws (eq. 6.13) */
		c.exponent = 1.5;
		eng_contact_eval(&c, dd, v0, &s);
		CHECK_REL(s.elastic_force, 5e7 * pow(r - 1e-3, 1.5), 1e-12, "hard law m = 3/2");
		c.exponent = 2.0 / 3.0;
		eng_contact_eval(&c, dd, v0, &s);
		CHECK_REL(s.elastic_force, 5e7 * pow(r - 1e-3, 2.0 / 3.0), 1e-12, "soft law m = 2/3");
		c.exponent = 1.0;

		/* damping force c v.u (eq. 6.15-6.17) and fast axial sliding (eq. 6.25-6.29) */
		double vv[3] = {0.02 * cos(ang), 0.02 * sin(ang), 0.05};
		eng_contact_eval(&c, dd, vv, &s);
		CHECK_REL(s.damping_force, 1.5e5 * 0.02, 1e-12, "damping force c v_t (eq. 6.15-6.16)");
		CHECK_REL(-s.g[2], -0.3 * (fe + 1.5e5 * 0.02), 1e-12,
			  "longitudinal friction -mu_l (f_e + f_d) sign(v_l) (eq. 6.25-6.27)");

		/* regularised transverse friction below eps (eq. 6.23): rolling without slip */
		/* v = v_theta e_theta with r Omega + R_d omega = slip > 0 */
		double slip = 0.4e-3, et[3] = {-sin(ang), cos(ang), 0}, vw[3];
		double vth = slip - c.disk_radius * c.rotation_speed;
		for (int i = 0; i < 3; i++)
			vw[i] = vth * et[i];
		eng_contact_eval(&c, dd, vw, &s);
		double k = (2 - slip / 1e-3) * slip / 1e-3;
		double ft = -s.g[0] * et[0] - s.g[1] * et[1];
		CHECK_REL(ft, -0.5 * fe * k, 1e-12,
			  "friction below eps: -mu f (2 - |v|/eps) |v|/eps (eq. 6.23)");
		double sl = sqrt(dot3(s.slip, s.slip));
		CHECK_REL(sl, slip, 1e-9, "slip velocity r Omega + R_d omega (eq. 6.20-6.21)");

		/* longitudinal friction moment R_d u x f_l */
		double va[3] = {0, 0, 0.03}, ex[3];
		eng_contact_eval(&c, dd, va, &s);
		double u[3] = {cos(ang), sin(ang), 0}, fl[3] = {0, 0, -0.3 * fe};
		cross3(u, fl, ex);
		CHECK(fabs(-s.g[3] - 0.1 * ex[0]) <= 1e-9 * fe && fabs(-s.g[4] - 0.1 * ex[1]) <= 1e-9 * fe,
		      "longitudinal friction moment R_d u x f_l (eq. 6.30)");
	}

	/* ---- tangents against central differences ---------------------------------------- */
	/* The displacement step 1e-9 m is 1e-5..1e-6 of the gap: truncation (h/gap)^2 < 1e-10;
	 * the velocity step 1e-8 m/s is 1e-5 of eps, the smallest velocity scale of the element:
	 * truncation < 1e-10 relative. Round-off: 1e-16 f / h relative to f/gap, ~1e-8. The 1e-6
	 * tolerance leaves two orders for both. */
	int nin = 0, nout = 0, nlaw[3] = {0, 0, 0};
	double worstK = 0, worstC = 0, worst_out = 0;
	for (int trial = 0; trial < 4000 && (nin < 600 || nout < 60); trial++) {
		eng_contact c;
		int law = trial % 3;
		random_element(&c, law);
		double ang = srand1(0, 2 * M_PI), r = c.clearance * srand1(0.5, 1.6);
		double u0[3] = {cos(ang), sin(ang), 0}, d[3], v[3];
		/* a transverse point at radius r in the plane normal to n, plus an axial offset */
		double t1[3], t2[3], e1[3] = {1, 0, 0};
		cross3(c.n, e1, t2);
		double l2 = sqrt(dot3(t2, t2));
		for (int i = 0; i < 3; i++)
			t2[i] /= l2;
		cross3(t2, c.n, t1);
		double ax = srand1(-5e-3, 5e-3);
		for (int i = 0; i < 3; i++)
			d[i] = r * (u0[0] * t1[i] + u0[1] * t2[i]) + ax * c.n[i];
		/* velocities from slow (regularised zones) to fast */
		int mode = trial % 4;
		double sc = mode == 0 ? 1e-3 : mode == 1 ? 0.02 : 0.5;
		for (int i = 0; i < 3; i++)
			v[i] = sc * srand1(-1, 1);
		if (mode == 3) { /* near rolling: slip within eps */
			double et[3];
			double uu[3];
			for (int i = 0; i < 3; i++)
				uu[i] = u0[0] * t1[i] + u0[1] * t2[i];
			cross3(c.n, uu, et);
			double vth = -c.disk_radius * c.rotation_speed + srand1(-0.8e-3, 0.8e-3);
			for (int i = 0; i < 3; i++)
				v[i] = vth * et[i] + srand1(-2e-4, 2e-4) * uu[i] +
				       srand1(-0.5e-3, 0.5e-3) * c.n[i];
		}
		eng_contact_state s0;
		eng_contact_eval(&c, d, v, &s0);
		if (near_kink(&c, &s0, v))
			continue;
		double Kfd[18], Cfd[18];
		for (int j = 0; j < 3; j++) {
			double dp[3], dm[3], vp[3], vm[3];
			memcpy(dp, d, sizeof(dp));
			memcpy(dm, d, sizeof(dm));
			memcpy(vp, v, sizeof(vp));
			memcpy(vm, v, sizeof(vm));
			double hq = 1e-9, hv = 1e-8;
			dp[j] += hq;
			dm[j] -= hq;
			vp[j] += hv;
			vm[j] -= hv;
			eng_contact_state a, b;
			eng_contact_eval(&c, dp, v, &a);
			eng_contact_eval(&c, dm, v, &b);
			for (int i = 0; i < 6; i++)
				Kfd[i + 6 * j] = (a.g[i] - b.g[i]) / (2 * hq);
			eng_contact_eval(&c, d, vp, &a);
			eng_contact_eval(&c, d, vm, &b);
			for (int i = 0; i < 6; i++)
				Cfd[i + 6 * j] = (a.g[i] - b.g[i]) / (2 * hv);
		}
		if (s0.in_contact) {
			nin++;
			nlaw[law]++;
			worstK = fmax(worstK, rel_diff(s0.K, Kfd));
			worstC = fmax(worstC, rel_diff(s0.C, Cfd));
		} else {
			nout++;
			for (int i = 0; i < 18; i++)
				worst_out = fmax(worst_out,
						 fabs(s0.K[i]) + fabs(Kfd[i]) + fabs(s0.C[i]) + fabs(Cfd[i]));
		}
	}
	CHECK(nin >= 600 && nout >= 60, "random states: %d in contact (linear %d, hard %d, soft %d), %d out",
	      nin, nlaw[0], nlaw[1], nlaw[2], nout);
	CHECK(worstK <= 1e-6, "stiffness K = dg/dd against central differences: worst rel %.2e (tol 1e-6)",
	      worstK);
	CHECK(worstC <= 1e-6, "damping C = dg/dv against central differences: worst rel %.2e (tol 1e-6)",
	      worstC);
	CHECK(worst_out == 0.0, "out of contact: zero tangents and zero differences (%.2e)", worst_out);
	return check_done();
}
