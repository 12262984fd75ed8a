/* engine/beam.c: the exact lateral beam element (rotating Timoshenko shaft under axial load,
 * planar, curved, beam-column; eq. 4.1-4.9, App. B-D) as a dynamic stiffness with its
 * clamped-clamped count, by scaled transfer matrices of short pieces and exact doubling. */
#include "lateral.h"

#include <float.h>
#include <math.h>
#include <string.h>

/* glibc defines CMPLX for GCC >= 4.7 only; clang (which says it is GCC 4.2) has the builtin */
#ifndef CMPLX
#define CMPLX(x, y) __builtin_complex((double)(x), (double)(y))
#endif

#define BEAM_TAYLOR_TERMS  18	/* Taylor terms of exp(X) for ||X||_1 <= 1/2: 2^-19/19! ~ 2e-23 */
#define BEAM_PD_MARGIN	   0.98 /* pieces keep 2 % clear of the positive-definiteness bound */

/* The parameters of the element ODE at (possibly complex-stepped) omega. */
typedef struct {
	eng_cplx k2; /* Omega^2 m~ */
	eng_cplx r2; /* rho I (Omega^2 - 2 spin Omega) */
	eng_cplx P;  /* axial compression */
} beam_par;

static beam_par beam_params(const eng_beam *b, eng_cplx z)
{
	beam_par p;
	double kap2 = b->curvature * b->curvature;
	if (b->param == ENG_BEAM_LOAD) {
		p.k2 = 0;
		p.r2 = 0;
		p.P = b->load + b->load_rate * z;
	} else {
		eng_cplx om = (b->whirl < 0 ? -1.0 : 1.0) * z;
		p.k2 = om * om * (b->mass - 2.0 * b->rot * kap2);
		p.r2 = b->rot * (om * om - 2.0 * b->spin * om);
		p.P = b->load;
	}
	return p;
}

/* 1/z by Smith's scaling (no overflow for any finite z != 0): C's complex division calls a
 * library routine on every quotient, which showed in the profile of the counts. */
static eng_cplx crecip(eng_cplx z)
{
	double a = creal(z), b = cimag(z);
	if (fabs(a) >= fabs(b)) {
		double t = b / a, d = a + b * t;
		return CMPLX(1.0 / d, -t / d);
	}
	double t = a / b, d = b + a * t;
	return CMPLX(t / d, -1.0 / d);
}

/* The 4x4 state matrix A (column-major) of y' = A y, y = [w, psi, S, M] (lateral.h):
 *   w' = (kGA psi + S)/(kGA - P), psi' = M/EI - w/R^2,
 *   S' = M/R^2 + (P/R^2 - Omega^2 m~) w, M' = -(S + P w') - r2 psi.
 * It is Hamiltonian (A12, A21 symmetric, A22 = -A11^T), so D comes out symmetric. */
static void beam_state_matrix(const eng_beam *b, const beam_par *p, eng_cplx *A)
{
	double kap2 = b->curvature * b->curvature;
	eng_cplx e = 1.0, f = 0.0;
	if (isfinite(b->ks)) {
		f = crecip(b->ks - p->P);
		e = b->ks * f;
	}
	memset(A, 0, 16 * sizeof *A);
#define A_(i, j) A[(i) + 4 * (j)]
	A_(0, 1) = e;
	A_(0, 2) = f;
	A_(1, 0) = -kap2;
	A_(1, 3) = 1.0 / b->ei;
	A_(2, 0) = p->P * kap2 - p->k2;
	A_(2, 3) = kap2;
	A_(3, 1) = -(p->P * e + p->r2);
	A_(3, 2) = -e;
#undef A_
}

/* Z = X Y (4x4). Written in real arithmetic: C's complex multiply calls a library routine
 * that checks for infinities on every product, which dominated the element's cost. */
static void mat4_mul(const eng_cplx *X, const eng_cplx *Y, eng_cplx *Z)
{
	double xr[16], xi[16], yr[16], yi[16];
	for (int k = 0; k < 16; k++) {
		xr[k] = creal(X[k]);
		xi[k] = cimag(X[k]);
		yr[k] = creal(Y[k]);
		yi[k] = cimag(Y[k]);
	}
	for (int j = 0; j < 4; j++)
		for (int i = 0; i < 4; i++) {
			double sr = 0, si = 0;
			for (int k = 0; k < 4; k++) {
				double ar = xr[i + 4 * k], ai = xi[i + 4 * k];
				double br = yr[k + 4 * j], bi = yi[k + 4 * j];
				sr += ar * br - ai * bi;
				si += ar * bi + ai * br;
			}
			Z[i + 4 * j] = CMPLX(sr, si);
		}
}

/* Z = X Y (4x4, real). */
static void mat4_mul_real(const double *X, const double *Y, double *Z)
{
	for (int j = 0; j < 4; j++)
		for (int i = 0; i < 4; i++) {
			double s = 0;
			for (int k = 0; k < 4; k++)
				s += X[i + 4 * k] * Y[k + 4 * j];
			Z[i + 4 * j] = s;
		}
}

/* Taylor polynomial of degree BEAM_TAYLOR_TERMS of exp(Y), ||Y||_1 <= 1/2, by Paterson and
 * Stockmeyer: with the powers P_i = Y^i (i < 4) and Z = Y^4,
 *   sum_k Y^k / k! = sum_j B_j Z^j,  B_j = sum_i P_i / (4 j + i)!,
 * evaluated by Horner in Z: 3 + 4 products of 4x4 matrices instead of 18. */
#define PS_BLOCKS ((BEAM_TAYLOR_TERMS) / 4 + 1)
static void taylor_coefs(double *c)
{
	c[0] = 1.0;
	for (int k = 1; k < 4 * PS_BLOCKS; k++)
		c[k] = k <= BEAM_TAYLOR_TERMS ? c[k - 1] / k : 0.0;
}

static void exp_series_real(const double *Y, double *E)
{
	double Pw[4][16], Z[16], B[16], tmp[16], c[4 * PS_BLOCKS];
	taylor_coefs(c);
	for (int i = 0; i < 16; i++) {
		Pw[0][i] = (i % 5 == 0) ? 1.0 : 0.0;
		Pw[1][i] = Y[i];
	}
	mat4_mul_real(Y, Y, Pw[2]);
	mat4_mul_real(Pw[2], Y, Pw[3]);
	mat4_mul_real(Pw[2], Pw[2], Z);
	for (int j = PS_BLOCKS - 1; j >= 0; j--) {
		for (int i = 0; i < 16; i++)
			B[i] = c[4 * j] * Pw[0][i] + c[4 * j + 1] * Pw[1][i] + c[4 * j + 2] * Pw[2][i] +
			       c[4 * j + 3] * Pw[3][i];
		if (j == PS_BLOCKS - 1) {
			memcpy(E, B, sizeof B);
		} else {
			mat4_mul_real(E, Z, tmp);
			for (int i = 0; i < 16; i++)
				E[i] = tmp[i] + B[i];
		}
	}
}

static void exp_series_cplx(const eng_cplx *Y, eng_cplx *E)
{
	eng_cplx Pw[4][16], Z[16], B[16], tmp[16];
	double c[4 * PS_BLOCKS];
	taylor_coefs(c);
	for (int i = 0; i < 16; i++) {
		Pw[0][i] = (i % 5 == 0) ? 1.0 : 0.0;
		Pw[1][i] = Y[i];
	}
	mat4_mul(Y, Y, Pw[2]);
	mat4_mul(Pw[2], Y, Pw[3]);
	mat4_mul(Pw[2], Pw[2], Z);
	for (int j = PS_BLOCKS - 1; j >= 0; j--) {
		for (int i = 0; i < 16; i++)
			B[i] = c[4 * j] * Pw[0][i] + c[4 * j + 1] * Pw[1][i] + c[4 * j + 2] * Pw[2][i] +
			       c[4 * j + 3] * Pw[3][i];
		if (j == PS_BLOCKS - 1) {
			memcpy(E, B, sizeof B);
		} else {
			mat4_mul(E, Z, tmp);
			for (int i = 0; i < 16; i++)
				E[i] = tmp[i] + B[i];
		}
	}
}

/* exp(X) by its Taylor series after scaling X by 2^-s to ||X||_1 <= 1/2, then s squarings.
 * Real X (every count, and each value without its complex-step derivative) takes a real path:
 * the same operations as the complex one with zero imaginary parts, a quarter of the work. */
static void mat4_exp(const eng_cplx *X, eng_cplx *E)
{
	double nrm = 0;
	int real = 1;
	for (int j = 0; j < 4; j++) {
		double c = 0;
		for (int i = 0; i < 4; i++) {
			c += cabs(X[i + 4 * j]);
			real &= cimag(X[i + 4 * j]) == 0.0;
		}
		nrm = c > nrm ? c : nrm;
	}
	int s = 0;
	while (nrm > 0.5 && s < 60) {
		nrm *= 0.5;
		s++;
	}
	double sc = ldexp(1.0, -s);
	if (real) {
		double Y[16], Er[16], tmp[16];
		for (int i = 0; i < 16; i++)
			Y[i] = creal(X[i]) * sc;
		exp_series_real(Y, Er);
		for (int k = 0; k < s; k++) {
			mat4_mul_real(Er, Er, tmp);
			memcpy(Er, tmp, sizeof tmp);
		}
		for (int i = 0; i < 16; i++)
			E[i] = Er[i];
		return;
	}
	eng_cplx Y[16], tmp[16];
	for (int i = 0; i < 16; i++)
		Y[i] = X[i] * sc;
	exp_series_cplx(Y, E);
	for (int k = 0; k < s; k++) {
		mat4_mul(E, E, tmp);
		memcpy(E, tmp, sizeof tmp);
	}
}

/* The buckling case in closed form: Omega = 0, straight, a real load P. With S' = 0 the state
 * equations reduce to psi'' + beta psi = -(e/EI) S, beta = P e / EI (e = kGA/(kGA - P),
 * f = 1/(kGA - P); Euler-Bernoulli: e = 1, f = 0), solved by c0 = cos sx, c1 = sin(sx)/s,
 * c2 = (1 - cos sx)/s^2, c3 = (sx - sin sx)/s^3 (s^2 = beta; c_k' = c_(k-1), c0' = -beta c1):
 *   w(x) = w0 + e c1 psi0 + (f x - e^2 c3/EI) S0 + e c2/EI M0,
 *   psi(x) = c0 psi0 - e c2/EI S0 + c1/EI M0,  S = S0,  M(x) = -P e c1 psi0 - e c1 S0 + c0 M0,
 * which is exp(A h) of beam_state_matrix exactly. The c_k are entire in beta: their series in
 * u = -beta h^2, |u| <= 1 on every piece (doublings keep |lambda| h <= 1, lambda^2 = -beta),
 * to 1/26! ~ 2.5e-27. A few flops per piece instead of the 4x4 exponential, which dominated
 * every count of a buckling chain (the load is the eigen-parameter: each trial load changes
 * every piece). Returns 0 when the case does not apply (the caller takes exp(A h)). */
#define COL_TERMS 12
static int column_transfer_real(const eng_beam *b, double P, double h, double *T)
{
	if (b->param != ENG_BEAM_LOAD || b->curvature != 0)
		return 0;
	double f = 0, e = 1;
	if (isfinite(b->ks)) {
		f = 1.0 / (b->ks - P);
		e = b->ks * f;
	}
	double u = -P * e / b->ei * h * h;
	if (!(fabs(u) <= 1.0))
		return 0;
	/* s_k = sum_n u^n / (2n + k)!, by Horner from n = COL_TERMS; rf[k] = 1/k! */
	static const double rf[2 * COL_TERMS + 4] = {
	    1.0, 1.0, 1.0 / 2, 1.0 / 6, 1.0 / 24, 1.0 / 120, 1.0 / 720, 1.0 / 5040, 1.0 / 40320,
	    1.0 / 362880, 1.0 / 3628800, 1.0 / 39916800, 1.0 / 479001600, 1.0 / 6227020800.0,
	    1.0 / 87178291200.0, 1.0 / 1307674368000.0, 1.0 / 20922789888000.0,
	    1.0 / 355687428096000.0, 1.0 / 6402373705728000.0, 1.0 / 121645100408832000.0,
	    1.0 / 2432902008176640000.0, 1.0 / 51090942171709440000.0, 1.0 / 1124000727777607680000.0,
	    1.0 / 25852016738884976640000.0, 1.0 / 620448401733239439360000.0,
	    1.0 / 15511210043330985984000000.0, 1.0 / 403291461126605635584000000.0,
	    1.0 / 10888869450418352160768000000.0};
	double s0 = rf[2 * COL_TERMS], s1 = rf[2 * COL_TERMS + 1], s2 = rf[2 * COL_TERMS + 2],
	       s3 = rf[2 * COL_TERMS + 3];
	for (int n = COL_TERMS - 1; n >= 0; n--) {
		s0 = s0 * u + rf[2 * n];
		s1 = s1 * u + rf[2 * n + 1];
		s2 = s2 * u + rf[2 * n + 2];
		s3 = s3 * u + rf[2 * n + 3];
	}
	double c0 = s0, c1 = h * s1, c2 = h * h * s2, c3 = h * h * h * s3, ei = b->ei;
	for (int i = 0; i < 16; i++)
		T[i] = 0;
#define T_(i, j) T[(i) + 4 * (j)]
	T_(0, 0) = 1.0;
	T_(0, 1) = e * c1;
	T_(0, 2) = f * h - e * e * c3 / ei;
	T_(0, 3) = e * c2 / ei;
	T_(1, 1) = c0;
	T_(1, 2) = -e * c2 / ei;
	T_(1, 3) = c1 / ei;
	T_(2, 2) = 1.0;
	T_(3, 1) = -P * e * c1;
	T_(3, 2) = -e * c1;
	T_(3, 3) = c0;
#undef T_
	return 1;
}

static int column_transfer(const eng_beam *b, const beam_par *p, double h, eng_cplx *T)
{
	double Tr[16];
	if (cimag(p->P) != 0 || p->k2 != 0 || p->r2 != 0 || !column_transfer_real(b, creal(p->P), h, Tr))
		return 0;
	for (int i = 0; i < 16; i++)
		T[i] = Tr[i];
	return 1;
}

/* State transfer matrix over one piece h: T = S^-1 exp(h S A S^-1) S with the dimensionless
 * state scaling S = diag(1/h, 1, h^2/EI, h/EI), so the series sees O(1) entries. */
static void piece_transfer(const eng_beam *b, const beam_par *p, double h, eng_cplx *T)
{
	eng_cplx A[16], X[16], E[16];
	if (column_transfer(b, p, h, T))
		return;
	double sc[4] = {1.0 / h, 1.0, h * h / b->ei, h / b->ei};
	beam_state_matrix(b, p, A);
	for (int j = 0; j < 4; j++)
		for (int i = 0; i < 4; i++)
			X[i + 4 * j] = h * sc[i] * A[i + 4 * j] / sc[j];
	mat4_exp(X, E);
	for (int j = 0; j < 4; j++)
		for (int i = 0; i < 4; i++)
			T[i + 4 * j] = E[i + 4 * j] * sc[j] / sc[i];
}

/* |z| as sqrt(x^2 + y^2), hypot (cabs) only where the squares leave the normal range: cabs's
 * scaling showed in the profile of the buckling counts. */
static double cmag(eng_cplx z)
{
	double a = creal(z), b = cimag(z), s = a * a + b * b;
	return s < DBL_MAX && s > 1e-290 ? sqrt(s) : cabs(z);
}

/* 2x2 inverse (column-major); returns 0 when numerically singular. */
static int inv2(const eng_cplx *M, eng_cplx *Mi)
{
	eng_cplx det = M[0] * M[3] - M[1] * M[2];
	double scale = cmag(M[0] * M[3]) + cmag(M[1] * M[2]);
	if (!(cmag(det) > 1e-13 * scale) || scale == 0)
		return 0;
	eng_cplx r = crecip(det);
	Mi[0] = M[3] * r;
	Mi[3] = M[0] * r;
	Mi[1] = -M[1] * r;
	Mi[2] = -M[2] * r;
	return 1;
}

static void mul2(const eng_cplx *X, const eng_cplx *Y, eng_cplx *Z)
{
	eng_cplx z0 = X[0] * Y[0] + X[2] * Y[1], z1 = X[1] * Y[0] + X[3] * Y[1];
	eng_cplx z2 = X[0] * Y[2] + X[2] * Y[3], z3 = X[1] * Y[2] + X[3] * Y[3];
	Z[0] = z0;
	Z[1] = z1;
	Z[2] = z2;
	Z[3] = z3;
}

/* 2x2 block (bi, bj) of a 4x4 column-major matrix, in and out. */
static void get_blk(const eng_cplx *M, int bi, int bj, eng_cplx *B)
{
	for (int j = 0; j < 2; j++)
		for (int i = 0; i < 2; i++)
			B[i + 2 * j] = M[(2 * bi + i) + 4 * (2 * bj + j)];
}
static void set_blk(eng_cplx *M, int bi, int bj, const eng_cplx *B)
{
	for (int j = 0; j < 2; j++)
		for (int i = 0; i < 2; i++)
			M[(2 * bi + i) + 4 * (2 * bj + j)] = B[i + 2 * j];
}

/* eq. 2.19 in the state [u; F] with f_left = -F(0), f_right = F(L):
 * D = [[TuF^-1 Tuu, -TuF^-1], [TFu - TFF TuF^-1 Tuu, TFF TuF^-1]]. */
static int dsm_from_transfer(const eng_cplx *T, eng_cplx *D)
{
	eng_cplx Tuu[4], TuF[4], TFu[4], TFF[4], Gi[4], a[4], b[4], c[4];
	get_blk(T, 0, 0, Tuu);
	get_blk(T, 0, 1, TuF);
	get_blk(T, 1, 0, TFu);
	get_blk(T, 1, 1, TFF);
	if (!inv2(TuF, Gi))
		return ENG_ESING;
	mul2(Gi, Tuu, a); /* D11 */
	set_blk(D, 0, 0, a);
	for (int i = 0; i < 4; i++)
		b[i] = -Gi[i];
	set_blk(D, 0, 1, b);
	mul2(TFF, a, c);
	for (int i = 0; i < 4; i++)
		c[i] = TFu[i] - c[i];
	set_blk(D, 1, 0, c);
	mul2(TFF, Gi, b);
	set_blk(D, 1, 1, b);
	return ENG_OK;
}

/* Negative eigenvalues of the real part of a 2x2 Hermitian pivot; -1 when it is singular. */
static int neg2(const eng_cplx *C)
{
	double a = creal(C[0]), d = creal(C[3]), o = 0.5 * (creal(C[1]) + creal(C[2]));
	double det = a * d - o * o, scale = fabs(a * d) + o * o;
	if (!(fabs(det) > 1e-13 * scale) || scale == 0)
		return -1;
	if (det < 0)
		return 1;
	return a < 0 ? 2 : 0;
}

/* D of two equal pieces in series: condense the middle node (an exact Schur complement).
 * C = D22 + D11; D' = [[D11 - D12 C^-1 D21, -D12 C^-1 D12], [-D21 C^-1 D21, D22 - D21 C^-1 D12]]. */
static int double_piece(eng_cplx *D, int *negs)
{
	eng_cplx D11[4], D12[4], D21[4], D22[4], C[4], Ci[4], X[4], Y[4], Z[4];
	get_blk(D, 0, 0, D11);
	get_blk(D, 0, 1, D12);
	get_blk(D, 1, 0, D21);
	get_blk(D, 1, 1, D22);
	for (int i = 0; i < 4; i++)
		C[i] = D22[i] + D11[i];
	int n = neg2(C);
	if (n < 0 || !inv2(C, Ci))
		return ENG_ESING;
	*negs = n;
	mul2(Ci, D21, X); /* C^-1 D21 */
	mul2(Ci, D12, Y); /* C^-1 D12 */
	mul2(D12, X, Z);
	for (int i = 0; i < 4; i++)
		Z[i] = D11[i] - Z[i];
	set_blk(D, 0, 0, Z);
	mul2(D12, Y, Z);
	for (int i = 0; i < 4; i++)
		Z[i] = -Z[i];
	set_blk(D, 0, 1, Z);
	mul2(D21, X, Z);
	for (int i = 0; i < 4; i++)
		Z[i] = -Z[i];
	set_blk(D, 1, 0, Z);
	mul2(D21, Y, Z);
	for (int i = 0; i < 4; i++)
		Z[i] = D22[i] - Z[i];
	set_blk(D, 1, 1, Z);
	return ENG_OK;
}

/* A bound on the characteristic exponents: |lambda|^2 <= 2 max(|e2|, sqrt|e4|) for
 * lambda^4 + e2 lambda^2 + e4 (Fujiwara), e2 = -tr(A^2)/2, e4 = det A (tr A = 0, A even). */
static double exponent_bound(const eng_beam *b, const beam_par *p)
{
	eng_cplx A[16], A2[16];
	beam_state_matrix(b, p, A);
	mat4_mul(A, A, A2);
	eng_cplx tr = A2[0] + A2[5] + A2[10] + A2[15];
	/* det A by cofactors of the 4x4 (A is sparse; general formula kept for clarity). */
	eng_cplx det = 0;
	for (int c = 0; c < 4; c++) {
		eng_cplx m3[9];
		int k = 0;
		for (int j = 0; j < 4; j++) {
			if (j == c)
				continue;
			for (int i = 1; i < 4; i++)
				m3[(i - 1) + 3 * k] = A[i + 4 * j];
			k++;
		}
		eng_cplx d3 = m3[0] * (m3[4] * m3[8] - m3[7] * m3[5]) -
			      m3[3] * (m3[1] * m3[8] - m3[7] * m3[2]) +
			      m3[6] * (m3[1] * m3[5] - m3[4] * m3[2]);
		det += ((c % 2) ? -1.0 : 1.0) * A[0 + 4 * c] * d3;
	}
	double e2 = cabs(-0.5 * tr), e4 = sqrt(cabs(det));
	return sqrt(2.0 * fmax(e2, e4));
}

/* Is the clamped-clamped operator of a piece of length h positive definite? With w = psi = 0
 * at both ends, Poincare (int v^2 <= (h/pi)^2 int v'^2), (a+b)^2 >= th a^2 - th/(1-th) b^2
 * (th = 1 straight, 1/2 curved) and w' = psi + gamma, (x+y)^2 <= (1+e) x^2 + (1+1/e) y^2:
 *   a >= (th EI - r mu) int psi'^2 + kGA int gamma^2 - c int w'^2,  mu = (h/pi)^2,
 *   c = P+ + mu (max(Omega^2 m~, 0) + EI/R^4 th/(1-th) + P-/R^2),  r = max(r2, 0),
 * which is positive for every admissible (w, psi) != 0 when B = th EI/mu - r > 0 and
 * c < kGA B/(kGA + B) (the best e). No clamped-clamped frequency (or buckling load) of the
 * piece then lies below omega: its J0 is 0. */
static int piece_is_definite(const eng_beam *b, const beam_par *p, double h)
{
	double mu = (h / M_PI) * (h / M_PI);
	double P = creal(p->P), kap2 = b->curvature * b->curvature;
	double th = kap2 > 0 ? 0.5 : 1.0;
	double qw = fmax(creal(p->k2), 0.0) + (kap2 > 0 ? b->ei * kap2 * kap2 : 0.0) + fmax(-P, 0.0) * kap2;
	double c = fmax(P, 0.0) + mu * qw;
	double B = th * b->ei / mu - fmax(creal(p->r2), 0.0);
	if (!(B > 0))
		return 0;
	double lim = isfinite(b->ks) ? b->ks * B / (b->ks + B) : B;
	return c <= BEAM_PD_MARGIN * lim;
}

static int beam_check(const eng_beam *b)
{
	if (!(b->length > 0) || !isfinite(b->length) || !(b->ei > 0) || !isfinite(b->ei) || !(b->ks > 0) ||
	    !(b->mass >= 0) || !isfinite(b->mass) || !(b->rot >= 0) || !isfinite(b->rot) ||
	    !isfinite(b->spin) || !isfinite(b->load) || !isfinite(b->load_rate) || !isfinite(b->curvature))
		return ENG_EINVAL;
	return ENG_OK;
}

/* ---- the buckling column in real arithmetic: the same steps as dsm_from_transfer and
 * double_piece (and their thresholds), on real 2x2 blocks ------------------------------ */
static int inv2r(const double *M, double *Mi)
{
	double det = M[0] * M[3] - M[1] * M[2], scale = fabs(M[0] * M[3]) + fabs(M[1] * M[2]);
	if (!(fabs(det) > 1e-13 * scale) || scale == 0)
		return 0;
	double r = 1.0 / det;
	Mi[0] = M[3] * r;
	Mi[3] = M[0] * r;
	Mi[1] = -M[1] * r;
	Mi[2] = -M[2] * r;
	return 1;
}

static void mul2r(const double *X, const double *Y, double *Z)
{
	double z0 = X[0] * Y[0] + X[2] * Y[1], z1 = X[1] * Y[0] + X[3] * Y[1];
	double z2 = X[0] * Y[2] + X[2] * Y[3], z3 = X[1] * Y[2] + X[3] * Y[3];
	Z[0] = z0;
	Z[1] = z1;
	Z[2] = z2;
	Z[3] = z3;
}

static void blk_r(const double *M, int bi, int bj, double *B, int set)
{
	for (int j = 0; j < 2; j++)
		for (int i = 0; i < 2; i++) {
			double *m = (double *)&M[(2 * bi + i) + 4 * (2 * bj + j)];
			if (set)
				*m = B[i + 2 * j];
			else
				B[i + 2 * j] = *m;
		}
}

static int column_dsm(const eng_beam *b, double P, double len, int kdoub, eng_cplx *D, int *j0)
{
	double T[16], Dr[16], Tuu[4], TuF[4], TFu[4], TFF[4], Gi[4], a[4], c[4], x[4];
	double h = ldexp(len, -kdoub);
	if (!column_transfer_real(b, P, h, T))
		return -1;
	blk_r(T, 0, 0, Tuu, 0);
	blk_r(T, 0, 1, TuF, 0);
	blk_r(T, 1, 0, TFu, 0);
	blk_r(T, 1, 1, TFF, 0);
	if (!inv2r(TuF, Gi))
		return ENG_ESING;
	mul2r(Gi, Tuu, a);
	blk_r(Dr, 0, 0, a, 1);
	for (int i = 0; i < 4; i++)
		x[i] = -Gi[i];
	blk_r(Dr, 0, 1, x, 1);
	mul2r(TFF, a, c);
	for (int i = 0; i < 4; i++)
		c[i] = TFu[i] - c[i];
	blk_r(Dr, 1, 0, c, 1);
	mul2r(TFF, Gi, x);
	blk_r(Dr, 1, 1, x, 1);
	int count = 0;
	for (int k = 0; k < kdoub; k++) {
		double D11[4], D12[4], D21[4], D22[4], C[4], Ci[4], X[4], Y[4], Z[4];
		blk_r(Dr, 0, 0, D11, 0);
		blk_r(Dr, 0, 1, D12, 0);
		blk_r(Dr, 1, 0, D21, 0);
		blk_r(Dr, 1, 1, D22, 0);
		for (int i = 0; i < 4; i++)
			C[i] = D22[i] + D11[i];
		double o = 0.5 * (C[1] + C[2]), det = C[0] * C[3] - o * o, scale = fabs(C[0] * C[3]) + o * o;
		if (!(fabs(det) > 1e-13 * scale) || scale == 0 || !inv2r(C, Ci))
			return ENG_ESING;
		int n = det < 0 ? 1 : C[0] < 0 ? 2 : 0; /* neg2 */
		mul2r(Ci, D21, X);
		mul2r(Ci, D12, Y);
		mul2r(D12, X, Z);
		for (int i = 0; i < 4; i++)
			Z[i] = D11[i] - Z[i];
		blk_r(Dr, 0, 0, Z, 1);
		mul2r(D12, Y, Z);
		for (int i = 0; i < 4; i++)
			Z[i] = -Z[i];
		blk_r(Dr, 0, 1, Z, 1);
		mul2r(D21, X, Z);
		for (int i = 0; i < 4; i++)
			Z[i] = -Z[i];
		blk_r(Dr, 1, 0, Z, 1);
		mul2r(D21, Y, Z);
		for (int i = 0; i < 4; i++)
			Z[i] = D22[i] - Z[i];
		blk_r(Dr, 1, 1, Z, 1);
		count = 2 * count + n;
	}
	for (int i = 0; i < 16; i++)
		D[i] = Dr[i];
	if (j0)
		*j0 = count;
	return ENG_OK;
}

/* D (and its J0) of the element of length len at complex parameter z; kdoub: doublings. */
static int dsm_at(const eng_beam *b, double len, eng_cplx z, int kdoub, eng_cplx *D, int *j0)
{
	beam_par p = beam_params(b, z);
	if (isfinite(b->ks) && !(creal(p.P) < b->ks))
		return ENG_EINVAL;
	if (cimag(p.P) == 0 && b->param == ENG_BEAM_LOAD) {
		int st = column_dsm(b, creal(p.P), len, kdoub, D, j0);
		if (st >= 0)
			return st;
	}
	double h = ldexp(len, -kdoub);
	eng_cplx T[16];
	piece_transfer(b, &p, h, T);
	int st = dsm_from_transfer(T, D);
	if (st)
		return st;
	int count = 0;
	for (int k = 0; k < kdoub; k++) {
		int n = 0;
		st = double_piece(D, &n);
		if (st)
			return st;
		count = 2 * count + n;
	}
	if (j0)
		*j0 = count;
	return ENG_OK;
}

/* Doublings needed for length len at real parameter omega: pieces with bounded exponents
 * (|lambda| h <= 1) and a provably positive definite clamped-clamped operator. */
static int doublings(const eng_beam *b, double len, double omega, int *kdoub)
{
	beam_par p = beam_params(b, omega);
	if (isfinite(b->ks) && !(creal(p.P) < b->ks))
		return ENG_EINVAL;
	/* the buckling column's exponents are 0, 0 and +-sqrt(-beta) exactly (column_transfer) */
	double rho = b->param == ENG_BEAM_LOAD && b->curvature == 0
			 ? sqrt(fabs(creal(p.P) * (isfinite(b->ks) ? b->ks / (b->ks - creal(p.P)) : 1.0) / b->ei))
			 : exponent_bound(b, &p);
	for (int k = 0; k <= ENG_BEAM_MAX_DOUBLINGS; k++) {
		double h = ldexp(len, -k);
		if (rho * h <= 1.0 && piece_is_definite(b, &p, h)) {
			*kdoub = k;
			return ENG_OK;
		}
	}
	return ENG_ERANGE;
}

static int beam_dsm_len(const eng_beam *b, double len, double omega, eng_cplx *D, eng_cplx *dD, int *j0)
{
	int k = 0;
	int st = beam_check(b);
	if (st || !isfinite(omega) || !(len > 0))
		return st ? st : ENG_EINVAL;
	st = doublings(b, len, omega, &k);
	if (st)
		return st;
	if (!dD) {
		st = dsm_at(b, len, omega, k, D, j0);
	} else {
		/* complex step: D(omega + i d) = D + i d dD/domega + O(d^2), exact to rounding */
		double d = 1e-20 * fmax(fabs(omega), 1.0);
		st = dsm_at(b, len, omega + I * d, k, D, j0);
		if (!st)
			for (int i = 0; i < 16; i++) {
				dD[i] = cimag(D[i]) / d;
				D[i] = creal(D[i]);
			}
	}
	if (!st && !dD)
		for (int i = 0; i < 16; i++)
			D[i] = creal(D[i]);
	return st;
}

int eng_beam_dsm(const void *data, double omega, unsigned flags, eng_cplx *D, eng_cplx *dD, int *j0)
{
	const eng_beam *b = data;
	return beam_dsm_len(b, b->length, omega, D, dD, j0);
}

int eng_beam_shape(const void *data, double omega, unsigned flags, double x, const eng_cplx *u, eng_cplx *out)
{
	const eng_beam *b = data;
	double L = b->length, tiny = 1e-12 * L;
	if (!(x >= -tiny && x <= L + tiny))
		return ENG_EINVAL;
	if (x <= tiny || x >= L - tiny) {
		int o = x <= tiny ? 0 : 2;
		out[0] = u[o];
		out[1] = u[o + 1];
		return ENG_OK;
	}
	eng_cplx Da[16], Db[16], C[4], Ci[4], A21[4], B12[4], r[2];
	int st = beam_dsm_len(b, x, omega, Da, NULL, NULL);
	if (!st)
		st = beam_dsm_len(b, L - x, omega, Db, NULL, NULL);
	if (st)
		return st;
	for (int j = 0; j < 2; j++)
		for (int i = 0; i < 2; i++)
			C[i + 2 * j] = Da[(2 + i) + 4 * (2 + j)] + Db[i + 4 * j];
	if (!inv2(C, Ci))
		return ENG_ESING;
	get_blk(Da, 1, 0, A21);
	get_blk(Db, 0, 1, B12);
	for (int i = 0; i < 2; i++)
		r[i] = -(A21[i] * u[0] + A21[i + 2] * u[1] + B12[i] * u[2] + B12[i + 2] * u[3]);
	out[0] = Ci[0] * r[0] + Ci[2] * r[1];
	out[1] = Ci[1] * r[0] + Ci[3] * r[1];
	return ENG_OK;
}

int eng_beam_transfer(const eng_beam *b, double omega, double len, eng_cplx *T)
{
	int st = beam_check(b);
	if (st || !(len > 0) || !isfinite(omega))
		return st ? st : ENG_EINVAL;
	beam_par p = beam_params(b, omega);
	if (isfinite(b->ks) && !(creal(p.P) < b->ks))
		return ENG_EINVAL;
	double rho = exponent_bound(b, &p);
	int k = 0;
	while (k < ENG_BEAM_MAX_DOUBLINGS && rho * ldexp(len, -k) > 1.0)
		k++;
	eng_cplx tmp[16];
	piece_transfer(b, &p, ldexp(len, -k), T);
	for (int i = 0; i < k; i++) {
		mat4_mul(T, T, tmp);
		memcpy(T, tmp, sizeof tmp);
	}
	return ENG_OK;
}

void eng_beam_section_props(const eng_model *m, const eng_section *s, double g, eng_beam_section *out)
{
	double ro = 0.5 * s->outer_diameter, ri = 0.5 * s->inner_diameter;
	double Ao = M_PI * ro * ro, Ai = M_PI * ri * ri, A = Ao - Ai;
	double I2 = 0.25 * M_PI * (ro * ro * ro * ro - ri * ri * ri * ri);
	const eng_material *mat = &s->material;
	out->ei = mat->youngs_modulus * I2;
	out->ks = mat->shear_coefficient > 0 && mat->shear_modulus > 0
		      ? mat->shear_coefficient * mat->shear_modulus * A
		      : INFINITY;
	out->mass = mat->density * A;
	out->rot = mat->density * I2;
	double rho_mud = (m->mud.present ? m->mud.density : 0.0);
	if (m->mud.present) /* eq. 4.12: rho_eff (Ao - Ai) */
		out->mass += rho_mud * (m->mud.added_mass_coefficient * Ao + Ai);
	/* buoyed weight per length of an open pipe full of mud: (rho - rho_mud) A g */
	out->weight = (mat->density - rho_mud) * A * g;
}

int eng_lateral_node_fn(const void *data, double omega, unsigned flags, eng_cplx *K, eng_cplx *dK)
{
	const eng_lateral_node *n = data;
	double om = omega, sg = n->whirl < 0 ? -1.0 : 1.0;
	int stat = n->param == ENG_BEAM_LOAD;
	double c = (flags & ENG_UNDAMPED) ? 0.0 : n->c;
	K[0] = n->k + (stat ? 0.0 : I * sg * om * c - n->mass * om * om);
	K[1] = K[2] = 0;
	K[3] = n->kr - (stat ? 0.0 : n->jt * om * om);
	if (dK) {
		dK[0] = stat ? 0.0 : I * sg * c - 2.0 * n->mass * om;
		dK[1] = dK[2] = 0;
		dK[3] = stat ? 0.0 : -2.0 * n->jt * om;
	}
	return ENG_OK;
}

int eng_beam_split(const void *data, double t, void *left, void *right)
{
	eng_beam *l = left, *r = right;
	*l = *r = *(const eng_beam *)data;
	l->length *= t;
	r->length -= l->length;
	return l->length > 0 && r->length > 0 ? ENG_OK : ENG_EINVAL;
}
