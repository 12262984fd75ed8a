/* engine/surface.c: the bit seen from a sensor (sec. 3.2.6, eq. 3.9-3.11): the bit force and
 * displacement (axial) or torque and angle (torsional) time histories from the force and
 * motion measured at a sensor, through the exact 2x2 dynamic stiffness of the string between
 * the sensor and the bit. Only the part below the sensor enters: the rig's uncertain
 * suspension (hook, travelling block) does not. */
#include "response.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bar.h"
#include "fft.h"

void eng_surface_result_free(eng_surface_result *r)
{
	if (!r)
		return;
	free(r->time_s);
	free(r->bit_force);
	free(r->bit_displacement);
	free(r);
}

int eng_surface_bar_chain_alloc(const eng_model *m, eng_field field, double sensor_at, eng_chain **out)
{
	int st = ENG_OK;
	eng_section *secs = NULL;
	eng_component *comps = NULL;
	if (!out)
		return ENG_EINVAL;
	*out = NULL;
	if (!m || (field != ENG_FIELD_AXIAL && field != ENG_FIELD_TORSIONAL) || !isfinite(sensor_at))
		return ENG_EINVAL;
	if ((st = eng_model_check(m)))
		return st;
	double L = eng_model_length(m), tol = 1e-9 * fmax(1.0, L);
	if (sensor_at < -tol || sensor_at > L - tol)
		return ENG_EINVAL; /* the sensor must have string below it */
	secs = calloc((size_t)m->nsections, sizeof *secs);
	comps = calloc((size_t)(m->ncomponents ? m->ncomponents : 1), sizeof *comps);
	if (!secs || !comps) {
		st = ENG_ENOMEM;
		goto out;
	}
	/* the sections below the sensor, the first one cut at the sensor */
	int ns = 0;
	double top = 0;
	for (int i = 0; i < m->nsections; i++) {
		double bot = top + m->sections[i].length;
		if (bot > sensor_at + tol) {
			secs[ns] = m->sections[i];
			secs[ns].length = bot - fmax(top, sensor_at);
			ns++;
		}
		top = bot;
	}
	/* the components strictly below the sensor, shifted; what sits at the sensor belongs to
	 * the part above (the sensor reads the string just below itself) */
	int nc = 0;
	for (int i = 0; i < m->ncomponents; i++)
		if (m->components[i].at > sensor_at + tol) {
			comps[nc] = m->components[i];
			comps[nc].at -= sensor_at;
			nc++;
		}
	eng_model sub = *m;
	sub.nsections = ns;
	sub.sections = secs;
	sub.ncomponents = nc;
	sub.components = comps;
	memset(&sub.top, 0, sizeof sub.top); /* free at the sensor: D_g is the substructure's own */
	sub.top.lateral.kind = ENG_LAT_FREE;
	double at0 = 0;
	int node = -1;
	if ((st = eng_bar_chain_alloc(&sub, field, &at0, 1, NULL, 0, out, &node)))
		goto out;
	if (node != 0 || eng_chain_order(*out) != 2) {
		eng_chain_free(*out);
		*out = NULL;
		st = ENG_EINVAL; /* a fixed bit leaves nothing to identify */
	}
out:
	free(secs);
	free(comps);
	return st;
}

/* ---- A..D of eq. 3.10 on the FFT grid (response.h: eng_surface_coef) ------------------ */

#define COEF_PANELS 64 /* panels over the band on the first level of the refinement */

int eng_surface_coef_exact(eng_chain *below, double omega, eng_cplx *abcd)
{
	if (!below || !abcd || !isfinite(omega) || eng_chain_order(below) != 2)
		return ENG_EINVAL;
	int ks = eng_rsp_master_index(below, (eng_rsp_point){0, 0});
	int kb = eng_rsp_master_index(below, (eng_rsp_point){eng_chain_nnodes(below) - 1, 0});
	if (ks < 0 || kb < 0)
		return ENG_EINVAL;
	eng_cplx D[4];
	int st = eng_chain_restrained(below, omega, 0, D, NULL);
	if (st == ENG_ESING && omega != 0)
		/* exactly on a clamped-clamped pole of D_g (undamped): A..D are entire, so a step of
		 * a relative 1e-9 changes them by about 1e-9 omega tau, far below the tolerance */
		st = eng_chain_restrained(below, omega * (1 + 1e-9), 0, D, NULL);
	if (st)
		return st;
	eng_cplx dss = D[ks + 2 * ks], dsb = D[ks + 2 * kb], dbs = D[kb + 2 * ks], dbb = D[kb + 2 * kb];
	if (dsb == 0 || !isfinite(creal(dsb)) || !isfinite(cimag(dsb)))
		return ENG_ESING;
	/* eq. 3.9 rearranged into eq. 3.10: X_b = A X_m + B F_m, F_b = C X_m + D F_m with
	 * A = -D_ss/D_sb, B = 1/D_sb, C = D_bs + D_bb A, D = D_bb/D_sb */
	eng_cplx A = -dss / dsb;
	abcd[0] = A;
	abcd[1] = 1.0 / dsb;
	abcd[2] = dbs + dbb * A;
	abcd[3] = dbb / dsb;
	for (int e = 0; e < 4; e++)
		if (!isfinite(creal(abcd[e])) || !isfinite(cimag(abcd[e])))
			return ENG_ESING;
	return ENG_OK;
}

void eng_surface_coef_free(eng_surface_coef *c)
{
	if (!c)
		return;
	free(c->node);
	c->node = NULL;
}

/* node i of the grid, i >= -1: node -1 is w = -step dw, the conjugate of node 1 (a real
 * system: T(-w) = conj T(w)) */
static const eng_cplx *coef_node(const eng_surface_coef *c, long i, eng_cplx *tmp)
{
	if (i >= 0)
		return c->node + 4 * (size_t)i;
	for (int e = 0; e < 4; e++)
		tmp[e] = conj(c->node[4 + e]);
	return tmp;
}

/* the cubic through nodes i-1..i+2 at x in [0, 1) of panel i */
static void coef_cubic(const eng_surface_coef *c, size_t i, double x, eng_cplx *abcd)
{
	eng_cplx tmp[4];
	const eng_cplx *a = coef_node(c, (long)i - 1, tmp), *b = c->node + 4 * i, *d = b + 4, *f = b + 8;
	double lm = -x * (x - 1) * (x - 2) / 6, l0 = (x + 1) * (x - 1) * (x - 2) / 2,
	       l1 = -(x + 1) * x * (x - 2) / 2, l2 = (x + 1) * x * (x - 1) / 6;
	for (int e = 0; e < 4; e++)
		abcd[e] = lm * a[e] + l0 * b[e] + l1 * d[e] + l2 * f[e];
}

void eng_surface_coef_at(const eng_surface_coef *c, size_t j, eng_cplx *abcd)
{
	size_t i = j / c->step, r = j % c->step;
	if (r == 0) {
		memcpy(abcd, c->node + 4 * i, 4 * sizeof(eng_cplx));
		return;
	}
	coef_cubic(c, i, (double)r / (double)c->step, abcd);
}

static int coef_eval(eng_chain *below, const eng_control *ctl, eng_surface_coef *c, double omega,
		     eng_cplx *abcd)
{
	int st;
	if ((c->evaluations & 255) == 0 && (st = eng_control_check(ctl)))
		return st;
	c->evaluations++;
	return eng_surface_coef_exact(below, omega, abcd);
}

int eng_surface_coef_build(eng_chain *below, double dw, size_t n, double tol, const eng_control *ctl,
			   eng_surface_coef *c)
{
	int st = ENG_OK;
	eng_cplx *mid = NULL;
	if (!c)
		return ENG_EINVAL;
	memset(c, 0, sizeof *c);
	if (!below || !isfinite(dw) || dw <= 0 || n < 1 || !isfinite(tol) || tol <= 0)
		return ENG_EINVAL;
	c->dw = dw;
	c->n = n;
	c->step = 1;
	while (c->step * 2 * COEF_PANELS <= n - 1)
		c->step *= 2;
	c->nnodes = (n - 1) / c->step + 3;
	if (!(c->node = malloc(sizeof(eng_cplx) * 4 * c->nnodes))) {
		st = ENG_ENOMEM;
		goto out;
	}
	for (size_t i = 0; i < c->nnodes; i++)
		if ((st = coef_eval(below, ctl, c, dw * (double)(i * c->step), c->node + 4 * i)))
			goto out;
	while (c->step > 1) {
		/* the middles of every panel: the exact values of the next level's new nodes */
		size_t np = c->nnodes - 1, h = c->step / 2;
		free(mid);
		if (!(mid = malloc(sizeof(eng_cplx) * 4 * np))) {
			st = ENG_ENOMEM;
			goto out;
		}
		double err[4] = {0, 0, 0, 0}, scale[4] = {0, 0, 0, 0};
		for (size_t i = 0; i < np; i++) {
			if ((st = coef_eval(below, ctl, c, dw * (double)(i * c->step + h), mid + 4 * i)))
				goto out;
			if (i * c->step > n - 1)
				continue; /* beyond the band: a node of the next level only */
			eng_cplx p[4];
			coef_cubic(c, i, 0.5, p);
			for (int e = 0; e < 4; e++)
				err[e] = fmax(err[e], cabs(p[e] - mid[4 * i + e]));
		}
		for (size_t i = 0; i < np; i++)
			for (int e = 0; e < 4; e++)
				scale[e] = fmax(scale[e], fmax(cabs(mid[4 * i + e]), cabs(c->node[4 * i + e])));
		/* the finer grid: the old nodes and the middles */
		size_t nn = (n - 1) / h + 3;
		eng_cplx *fine = malloc(sizeof(eng_cplx) * 4 * nn);
		if (!fine) {
			st = ENG_ENOMEM;
			goto out;
		}
		for (size_t i = 0; i < nn; i++)
			memcpy(fine + 4 * i, (i & 1) ? mid + 4 * (i / 2) : c->node + 4 * (i / 2),
			       4 * sizeof(eng_cplx));
		free(c->node);
		c->node = fine;
		c->nnodes = nn;
		c->step = h;
		int pass = 1;
		for (int e = 0; e < 4; e++) {
			c->err[e] = err[e];
			c->scale[e] = scale[e];
			if (!(err[e] <= tol * scale[e]))
				pass = 0;
		}
		if (pass)
			break;
	}
	if (c->step == 1)
		for (int e = 0; e < 4; e++)
			c->err[e] = 0; /* every bin exact */
out:
	free(mid);
	if (st)
		eng_surface_coef_free(c);
	return st;
}

/* The FFT length for a record of n samples: at least 2n (zero padding: no wrap-around of the
 * circular convolution within the record), of the form 2^a, 3 2^a or 5 2^a, whichever is the
 * smallest: FFTW's radix-2 codelets run these 1.5x faster than the smallest 2^a 3^b 5^c of
 * many radix-5 passes (2 000 000 = 2^7 5^6 for 10^6 samples). */
static size_t surface_fft_size(size_t n2)
{
	size_t best = 0;
	for (size_t f = 1; f <= 5; f += 2) {
		size_t N = f;
		while (N < n2)
			N *= 2;
		if (!best || N < best)
			best = N;
	}
	return best;
}

int eng_surface_identify(eng_chain *below, eng_field field, const eng_surface_signals *in,
			 const eng_control *ctl, eng_surface_result **out)
{
	int st = ENG_OK;
	double *buf = NULL, *wt = NULL;
	eng_cplx *Xm = NULL, *Fm = NULL;
	eng_surface_result *r = NULL;
	eng_surface_coef coef = {0};
	if (!out)
		return ENG_EINVAL;
	*out = NULL;
	if (!below || !in || in->n < 2 || !isfinite(in->dt) || in->dt <= 0 || !in->force || !in->motion ||
	    (in->motion_kind != ENG_QTY_DISPLACEMENT && in->motion_kind != ENG_QTY_VELOCITY &&
	     in->motion_kind != ENG_QTY_ACCELERATION) ||
	    (field != ENG_FIELD_AXIAL && field != ENG_FIELD_TORSIONAL) || eng_chain_order(below) != 2)
		return ENG_EINVAL;
	int ks = eng_rsp_master_index(below, (eng_rsp_point){0, 0});
	int kb = eng_rsp_master_index(below, (eng_rsp_point){eng_chain_nnodes(below) - 1, 0});
	if (ks < 0 || kb < 0)
		return ENG_EINVAL;
	int n = in->n;
	size_t N = surface_fft_size(2 * (size_t)n), nc = N / 2 + 1;
	buf = calloc(N, sizeof(double));
	Xm = malloc(sizeof(eng_cplx) * nc);
	Fm = malloc(sizeof(eng_cplx) * nc);
	r = calloc(1, sizeof *r);
	if (!buf || !Xm || !Fm || !r) {
		st = ENG_ENOMEM;
		goto out;
	}
	r->n = n;
	r->time_s = malloc(sizeof(double) * (size_t)n);
	r->bit_force = malloc(sizeof(double) * (size_t)n);
	r->bit_displacement = malloc(sizeof(double) * (size_t)n);
	if (!r->time_s || !r->bit_force || !r->bit_displacement) {
		st = ENG_ENOMEM;
		goto out;
	}
	/* the force the part above applies on the substructure at the sensor: minus the tension
	 * (axial), plus the transmitted torque (torsional); zero-padded to 2n */
	double sg = field == ENG_FIELD_AXIAL ? -1.0 : 1.0;
	for (int i = 0; i < n; i++) {
		if (!isfinite(in->force[i]) || !isfinite(in->motion[i])) {
			st = ENG_EINVAL;
			goto out;
		}
		buf[i] = sg * in->force[i];
	}
	if ((st = eng_fft_r2c(N, buf, Fm)))
		goto out;
	if ((st = eng_rsp_displacement_from(in->motion_kind, n, in->dt, in->motion, buf)))
		goto out;
	if ((st = eng_fft_r2c(N, buf, Xm)))
		goto out;
	if ((st = eng_surface_coef_build(below, 2 * M_PI / ((double)N * in->dt), nc, ENG_SURF_COEF_TOL, ctl,
					 &coef)))
		goto out;
	if (!(wt = malloc(sizeof(double) * 4 * coef.step))) {
		st = ENG_ENOMEM;
		goto out;
	}
	for (size_t q = 0; q < coef.step; q++) {
		/* the cubic's weights at offset q of a panel, as coef_cubic's */
		double x = (double)q / (double)coef.step;
		wt[4 * q] = -x * (x - 1) * (x - 2) / 6;
		wt[4 * q + 1] = (x + 1) * (x - 1) * (x - 2) / 2;
		wt[4 * q + 2] = -(x + 1) * x * (x - 2) / 2;
		wt[4 * q + 3] = (x + 1) * x * (x - 1) / 6;
	}
	for (size_t i = 0, j = 0; j < nc; i++) {
		eng_cplx tmp[4];
		const eng_cplx *a = coef_node(&coef, (long)i - 1, tmp), *b = coef.node + 4 * i, *d = b + 4,
			       *f = b + 8;
		for (size_t q = 0; q < coef.step && j < nc; q++, j++) {
			const double *w = wt + 4 * q;
			eng_cplx T[4], xm = Xm[j];
			for (int e = 0; e < 4; e++)
				T[e] = w[0] * a[e] + w[1] * b[e] + w[2] * d[e] + w[3] * f[e];
			eng_cplx xb = T[0] * xm + T[1] * Fm[j]; /* eq. 3.10 */
			Fm[j] = T[2] * xm + T[3] * Fm[j];
			Xm[j] = xb;
		}
	}
	/* eq. 3.11 */
	if ((st = eng_fft_c2r(N, Xm, buf)))
		goto out;
	memcpy(r->bit_displacement, buf, sizeof(double) * (size_t)n);
	if ((st = eng_fft_c2r(N, Fm, buf)))
		goto out;
	memcpy(r->bit_force, buf, sizeof(double) * (size_t)n);
	for (int i = 0; i < n; i++)
		r->time_s[i] = i * in->dt;
	r->nfft = N;
	r->df_hz = 1.0 / ((double)N * in->dt);
	r->frf_evaluations = coef.evaluations;
	r->coef_step = coef.step;
	memcpy(r->coef_error, coef.err, sizeof r->coef_error);
	*out = r;
	r = NULL;
out:
	free(buf);
	free(Xm);
	free(Fm);
	free(wt);
	eng_surface_coef_free(&coef);
	eng_surface_result_free(r);
	return st;
}
