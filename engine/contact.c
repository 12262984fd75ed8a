/* engine/contact.c: the disk-holewall contact element of thesis sec. 6.3: detection
 * (eq. 6.7-6.11), wall force laws, damping, friction and their consistent tangents (contact.h).
 *
 * Where the printed equations and the mechanics disagree, the mechanics is followed:
 * - eq. 6.20a: the disk surface at the contact point R_d u moves at omega x (R_d u) =
 *   R_d omega (n x u); the printed R_d (u x omega) has the opposite sign and would make the
 *   friction drive the disk. The static case, eq. 6.19, agrees with this choice.
 * - eq. 6.20b: only the in-plane part of the centre's velocity slides transversally,
 *   P v - (v.u) u with P = I - n n^T, so axial motion is resisted by eq. 6.25-6.30 alone.
 * - eq. 6.28/6.29: friction opposes the longitudinal velocity, f_l = -mu_l N sgn_eps(v_l) n,
 *   with the odd regularisation sgn_eps(v) = (2 - |v|/eps) v/eps below eps (the printed
 *   (2 - v/eps) is not odd); eq. 6.23 uses the same law on the vector v^t.
 * - eq. 6.30: the moment of a force F applied at R_d u is R_d u x F for both frictions
 *   (6.24 prints it so, 6.30 prints n x u).
 * - the normal force f_e + f_d is clipped at zero: a wall that recedes faster than the disk
 *   does not pull it (eq. 6.15 alone would).
 * - the tangents are the exact derivatives of these forces (eq. 6.33-6.52 carry index typos
 *   in 6.50; the dynamic case, eq. 6.47-6.48, is only stated); tests check them against
 *   finite differences. */
#include "contact.h"

#include <math.h>
#include <string.h>

int eng_contact_check(const eng_contact *c)
{
	if (!c)
		return ENG_EINVAL;
	double nn = c->n[0] * c->n[0] + c->n[1] * c->n[1] + c->n[2] * c->n[2];
	for (int i = 0; i < 3; i++)
		if (!isfinite(c->n[i]))
			return ENG_EINVAL;
	if (!(fabs(nn - 1.0) <= 1e-9) || !isfinite(c->clearance) || c->clearance < 0 ||
	    !isfinite(c->stiffness) || c->stiffness < 0 || !isfinite(c->exponent) || !(c->exponent > 0) ||
	    !isfinite(c->damping) || c->damping < 0 || !isfinite(c->friction) || c->friction < 0 ||
	    !isfinite(c->axial_friction) || c->axial_friction < 0 || !isfinite(c->disk_radius) ||
	    c->disk_radius < 0 || !isfinite(c->rotation_speed) || !isfinite(c->epsilon) || !(c->epsilon > 0))
		return ENG_EINVAL;
	return ENG_OK;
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

/* [a]x B for a 3 x 3 column-major B: the columns a x B(:, j). */
static void cross_mat(const double *a, const double *B, double *out)
{
	for (int j = 0; j < 3; j++)
		cross3(a, B + 3 * j, out + 3 * j);
}

/* eq. 6.23/6.29: the regularised sign of a scalar and its derivative. */
static double sgn_eps(double x, double eps, double *dx)
{
	double ax = fabs(x);
	if (ax >= eps) {
		*dx = 0.0;
		return x > 0 ? 1.0 : -1.0;
	}
	*dx = 2.0 / eps - 2.0 * ax / (eps * eps);
	return (2.0 - ax / eps) * x / eps;
}

void eng_contact_eval(const eng_contact *c, const double d[3], const double v[3], eng_contact_state *s)
{
	memset(s, 0, sizeof(*s));
	const double *n = c->n;
	/* eq. 6.8-6.9: transverse displacement; eq. 6.11: contact direction */
	double dn = dot3(d, n), dt[3], P[9];
	for (int i = 0; i < 3; i++)
		dt[i] = d[i] - dn * n[i];
	for (int j = 0; j < 3; j++)
		for (int i = 0; i < 3; i++)
			P[i + 3 * j] = (i == j) - n[i] * n[j];
	double del = sqrt(dot3(dt, dt));
	s->gap = del - c->clearance;
	if (!(del > 0.0))
		return;
	double u[3] = {dt[0] / del, dt[1] / del, dt[2] / del};
	memcpy(s->u, u, sizeof(u));
	/* eq. 6.10 */
	if (!(s->gap > 0.0))
		return;
	s->in_contact = 1;
	/* du/dd = (P - u u^T) / |d_t| (eq. 6.36 with eq. 6.35 = u^T) */
	double A[9];
	for (int j = 0; j < 3; j++)
		for (int i = 0; i < 3; i++)
			A[i + 3 * j] = (P[i + 3 * j] - u[i] * u[j]) / del;
	/* eq. 6.12-6.13: elastic force; eq. 6.15-6.16: damping */
	double m = c->exponent, gm = pow(s->gap, m);
	double fe = c->stiffness * gm;
	double dfe = c->stiffness * m * gm / s->gap; /* d f_e / d|d_t|, eq. 6.34 */
	double vn = dot3(v, u), Av[3];
	for (int i = 0; i < 3; i++)
		Av[i] = A[i] * v[0] + A[i + 3] * v[1] + A[i + 6] * v[2];
	double fd = c->damping * vn;
	s->elastic_force = fe;
	s->damping_force = fd;
	double N = fe + fd, dNq[3], dNv[3];
	for (int j = 0; j < 3; j++) {
		dNq[j] = dfe * u[j] + c->damping * Av[j]; /* eq. 6.34 + 6.39 */
		dNv[j] = c->damping * u[j];		  /* eq. 6.40 */
	}
	if (!(N > 0.0)) {
		N = 0.0;
		memset(dNq, 0, sizeof(dNq));
		memset(dNv, 0, sizeof(dNv));
	}
	s->normal_force = N;
	/* eq. 6.20-6.21: the contact point's transverse sliding velocity */
	double nxu[3], w[3];
	cross3(n, u, nxu);
	double rw = c->disk_radius * c->rotation_speed;
	double Pv[3];
	for (int i = 0; i < 3; i++)
		Pv[i] = v[i] - dot3(v, n) * n[i];
	for (int i = 0; i < 3; i++)
		w[i] = Pv[i] - vn * u[i] + rw * nxu[i];
	memcpy(s->slip, w, sizeof(w));
	/* dw/dd = -u (A v)^T - v_n A + R_d omega [n]x A ;  dw/dv = P - u u^T */
	double Wq[9], Wv[9], nA[9];
	cross_mat(n, A, nA);
	for (int j = 0; j < 3; j++)
		for (int i = 0; i < 3; i++) {
			Wq[i + 3 * j] = -u[i] * Av[j] - vn * A[i + 3 * j] + rw * nA[i + 3 * j];
			Wv[i + 3 * j] = P[i + 3 * j] - u[i] * u[j];
		}
	/* eq. 6.23: regularised direction e(w) and its Jacobian E */
	double eps = c->epsilon, sw = sqrt(dot3(w, w)), e[3], E[9];
	if (sw >= eps) {
		for (int i = 0; i < 3; i++)
			e[i] = w[i] / sw;
		for (int j = 0; j < 3; j++)
			for (int i = 0; i < 3; i++)
				E[i + 3 * j] = ((i == j) - e[i] * e[j]) / sw;
	} else {
		double k = (2.0 - sw / eps) / eps;
		for (int i = 0; i < 3; i++)
			e[i] = k * w[i];
		for (int j = 0; j < 3; j++)
			for (int i = 0; i < 3; i++)
				E[i + 3 * j] = k * (i == j) - (sw > 0 ? w[i] * w[j] / (sw * eps * eps) : 0.0);
	}
	/* eq. 6.18, 6.22: f_t = -mu_t N e ; eq. 6.25-6.29: f_l = -mu_l N sgn_eps(v_l) n */
	double mt = c->friction, ml = c->axial_friction, dsl;
	double sl = sgn_eps(dot3(v, n), eps, &dsl);
	double Ff[3], Fq[9], Fv[9]; /* friction force on the structure and its derivatives */
	for (int i = 0; i < 3; i++)
		Ff[i] = -mt * N * e[i] - ml * N * sl * n[i];
	for (int j = 0; j < 3; j++)
		for (int i = 0; i < 3; i++) {
			double EWq = 0, EWv = 0;
			for (int k = 0; k < 3; k++) {
				EWq += E[i + 3 * k] * Wq[k + 3 * j];
				EWv += E[i + 3 * k] * Wv[k + 3 * j];
			}
			Fq[i + 3 * j] = -mt * (e[i] * dNq[j] + N * EWq) - ml * sl * n[i] * dNq[j];
			Fv[i + 3 * j] =
			    -mt * (e[i] * dNv[j] + N * EWv) - ml * n[i] * (sl * dNv[j] + N * dsl * n[j]);
		}
	s->friction_force = sqrt(dot3(Ff, Ff));
	/* total force on the structure: -N u + friction; moment R_d u x friction (eq. 6.24) */
	double Mo[3], uF[9], Fu[9], uFv[9];
	cross3(u, Ff, Mo);
	cross_mat(u, Fq, uF);
	cross_mat(Ff, A, Fu);
	cross_mat(u, Fv, uFv);
	double Rd = c->disk_radius;
	for (int i = 0; i < 3; i++) {
		s->g[i] = -(-N * u[i] + Ff[i]);
		s->g[3 + i] = -Rd * Mo[i];
	}
	for (int j = 0; j < 3; j++)
		for (int i = 0; i < 3; i++) {
			double Fnq = -(u[i] * dNq[j] + N * A[i + 3 * j]), Fnv = -u[i] * dNv[j];
			s->K[i + 6 * j] = -(Fnq + Fq[i + 3 * j]);
			s->C[i + 6 * j] = -(Fnv + Fv[i + 3 * j]);
			s->K[3 + i + 6 * j] = -Rd * (uF[i + 3 * j] - Fu[i + 3 * j]);
			s->C[3 + i + 6 * j] = -Rd * uFv[i + 3 * j];
		}
}
