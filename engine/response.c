/* engine/response.c: frequency response (eq. 2.21), transfer functions to any quantity, the
 * time response through the FFT with verified steps (eq. 2.29-2.30) and force
 * identification (eq. 2.34), for any chain (see response.h). */
#include "response.h"

#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bar.h"
#include "fft.h"

#define DECAY_SHARE	 0.1  /* the impulse response must fall below DECAY_SHARE * tol of its peak */
#define OUT_POINTS	 1000 /* default output samples over the window */
#define STEPS_PER_PERIOD 20   /* default output samples per period of the excitation bandwidth */
#define BAND_FACTOR	 8    /* first band of the transfer functions: 8x the excitation bandwidth */
#define MIN_BAND_SAMPLES 64   /* ... and at least 64 band samples over the window */
#define TAPER_PERIODS	 4    /* the force's taper past the window: 4 periods of the bandwidth */

/* ---- Internal force of the bar fields ------------------------------------------------ */

/* Tension (axial) or transmitted torque (torsional) at a node, in the element below it (the
 * element above at the last node): from the element's end forces D_e u. At an element's top
 * end the rest of the string applies f_top = (D_e u)_0: tension -f_top, transmitted torque
 * +f_top; at its bottom end f_bot = (D_e u)_1: tension +f_bot, torque -f_bot. */
static int bar_force(const eng_model *m, eng_field field, const eng_chain *c, double omega, unsigned flags,
		     const eng_cplx *u, int node, int dof, eng_cplx *force)
{
	int nn = eng_chain_nnodes(c);
	if (dof != 0 || node < 0 || node >= nn || nn < 2)
		return ENG_EINVAL;
	int top = node < nn - 1, e = top ? node : nn - 2;
	eng_cplx D[4];
	int st = eng_chain_element_dsm(c, e, omega, flags, D, NULL); /* eq. 3.3, or the sub's spring */
	if (st)
		return st;
	double sg = field == ENG_FIELD_AXIAL ? 1.0 : -1.0;
	if (top)
		*force = -sg * (D[0] * u[e] + D[2] * u[e + 1]);
	else
		*force = sg * (D[1] * u[e] + D[3] * u[e + 1]);
	return ENG_OK;
}

static int bar_force_axial(const void *ctx, const eng_chain *c, double omega, unsigned flags,
			   const eng_cplx *u, int node, int dof, eng_cplx *force)
{
	return bar_force(ctx, ENG_FIELD_AXIAL, c, omega, flags, u, node, dof, force);
}

static int bar_force_torsional(const void *ctx, const eng_chain *c, double omega, unsigned flags,
			       const eng_cplx *u, int node, int dof, eng_cplx *force)
{
	return bar_force(ctx, ENG_FIELD_TORSIONAL, c, omega, flags, u, node, dof, force);
}

eng_rsp_system eng_rsp_bar_system(eng_chain *c, const eng_model *m, eng_field field)
{
	eng_rsp_system s = {c, 0, field == ENG_FIELD_TORSIONAL ? bar_force_torsional : bar_force_axial, m};
	return s;
}

/* ---- Frequency response ---------------------------------------------------------------- */

int eng_rsp_master_index(const eng_chain *c, eng_rsp_point p)
{
	int order = eng_chain_order(c);
	for (int k = 0; k < order; k++) {
		int node, dof;
		if (eng_chain_master_dof(c, k, &node, &dof) == ENG_OK && node == p.node && dof == p.dof)
			return k;
	}
	return -1;
}

/* D_g at omega and its LU factors: a (order^2) and ipiv (order) are the caller's. */
static int dg_factor(const eng_rsp_system *s, double omega, int order, eng_cplx *a, lapack_int *ipiv)
{
	int st = eng_chain_restrained(s->chain, omega, s->flags, a, NULL);
	if (st)
		return st;
	for (int i = 0; i < order * order; i++)
		if (!isfinite(creal(a[i])) || !isfinite(cimag(a[i])))
			return ENG_ESING;
	lapack_int info =
	    LAPACKE_zgetrf(LAPACK_COL_MAJOR, order, order, (lapack_complex_double *)a, order, ipiv);
	if (info > 0)
		return ENG_ESING;
	return info < 0 ? ENG_ELAPACK : ENG_OK;
}

int eng_rsp_frf_matrix(const eng_rsp_system *s, double omega, eng_cplx *H)
{
	if (!s || !s->chain || !H || !isfinite(omega))
		return ENG_EINVAL;
	int order = eng_chain_order(s->chain), st;
	if (order < 1)
		return ENG_EINVAL;
	eng_cplx *a = malloc(sizeof(eng_cplx) * (size_t)order * (size_t)order);
	lapack_int *ipiv = malloc(sizeof(lapack_int) * (size_t)order);
	if (!a || !ipiv) {
		st = ENG_ENOMEM;
		goto out;
	}
	if ((st = dg_factor(s, omega, order, a, ipiv)))
		goto out;
	for (int i = 0; i < order * order; i++)
		H[i] = i % (order + 1) == 0 ? 1 : 0;
	lapack_int info = LAPACKE_zgetrs(LAPACK_COL_MAJOR, 'N', order, order, (lapack_complex_double *)a,
					 order, ipiv, (lapack_complex_double *)H, order);
	st = info ? ENG_ELAPACK : ENG_OK;
out:
	free(a);
	free(ipiv);
	return st;
}

static int point_ok(const eng_chain *c, eng_rsp_point p)
{
	return p.node >= 0 && p.node < eng_chain_nnodes(c) && p.dof >= 0 && p.dof < eng_chain_nd(c);
}

/* (i w)^p for displacement (p 0), velocity (1), acceleration (2) */
static eng_cplx qty_factor(eng_quantity q, double omega)
{
	switch (q) {
	case ENG_QTY_VELOCITY:
		return I * omega;
	case ENG_QTY_ACCELERATION:
		return -omega * omega;
	default:
		return 1;
	}
}

int eng_rsp_frf(const eng_rsp_system *s, eng_rsp_point in, eng_rsp_point out, eng_quantity q, double omega,
		eng_cplx *h)
{
	if (!s || !s->chain || !h || !isfinite(omega) || !point_ok(s->chain, in) ||
	    !point_ok(s->chain, out) || q < ENG_QTY_DISPLACEMENT || q > ENG_QTY_FORCE)
		return ENG_EINVAL;
	if (q == ENG_QTY_FORCE && !s->internal_force)
		return ENG_EUNSUPPORTED;
	eng_chain *c = s->chain;
	int ki = eng_rsp_master_index(c, in), ko = eng_rsp_master_index(c, out), st;
	eng_cplx *a = NULL, *f = NULL, *u = NULL;
	lapack_int *ipiv = NULL;
	if (q != ENG_QTY_FORCE && ki >= 0 && ko >= 0) {
		/* eq. 2.21: column ki of H = D_g^-1 */
		int order = eng_chain_order(c);
		a = malloc(sizeof(eng_cplx) * (size_t)order * (size_t)(order + 1));
		ipiv = malloc(sizeof(lapack_int) * (size_t)order);
		if (!a || !ipiv) {
			st = ENG_ENOMEM;
			goto out;
		}
		if ((st = dg_factor(s, omega, order, a, ipiv)))
			goto out;
		eng_cplx *x = a + (size_t)order * (size_t)order;
		for (int i = 0; i < order; i++)
			x[i] = i == ki ? 1 : 0;
		if (LAPACKE_zgetrs(LAPACK_COL_MAJOR, 'N', order, 1, (lapack_complex_double *)a, order, ipiv,
				   (lapack_complex_double *)x, order)) {
			st = ENG_ELAPACK;
			goto out;
		}
		*h = x[ko] * qty_factor(q, omega);
		st = ENG_OK;
		goto out;
	}
	/* the full nodal response to a unit load at the input (eq. 2.31-2.32 by condensation) */
	int nd = eng_chain_nd(c), tot = eng_chain_nnodes(c) * nd;
	f = calloc((size_t)tot, sizeof(eng_cplx));
	u = calloc((size_t)tot, sizeof(eng_cplx));
	if (!f || !u) {
		st = ENG_ENOMEM;
		goto out;
	}
	f[in.node * nd + in.dof] = 1;
	if ((st = eng_chain_solve(c, omega, s->flags, f, u)))
		goto out;
	for (int i = 0; i < tot; i++)
		if (!isfinite(creal(u[i])) || !isfinite(cimag(u[i]))) {
			st = ENG_ESING;
			goto out;
		}
	if (q == ENG_QTY_FORCE)
		st = s->internal_force(s->force_ctx, c, omega, s->flags, u, out.node, out.dof, h);
	else
		*h = u[out.node * nd + out.dof] * qty_factor(q, omega);
out:
	free(a);
	free(ipiv);
	free(f);
	free(u);
	return st;
}

int eng_rsp_frequency(const eng_rsp_system *s, eng_rsp_point in, eng_rsp_point out, eng_quantity q,
		      const double *freq_hz, int n, const eng_control *ctl, eng_cplx *h)
{
	if (n < 0 || (n && (!freq_hz || !h)))
		return ENG_EINVAL;
	for (int i = 0; i < n; i++) {
		int st;
		if (!isfinite(freq_hz[i]))
			return ENG_EINVAL;
		if ((i & 63) == 0) {
			if ((st = eng_control_check(ctl)))
				return st;
			eng_control_progress(ctl, (double)i / n);
		}
		if ((st = eng_rsp_frf(s, in, out, q, 2 * M_PI * freq_hz[i], &h[i])))
			return st;
	}
	return ENG_OK;
}

/* ---- Excitations ------------------------------------------------------------------------- */

int eng_exc_check(const eng_excitation *e)
{
	if (!e || !isfinite(e->amplitude) || !isfinite(e->start) || e->start < 0 || !isfinite(e->duration))
		return ENG_EINVAL;
	switch (e->kind) {
	case ENG_EXC_SINE:
		return isfinite(e->frequency) && e->frequency > 0 && isfinite(e->phase) ? ENG_OK : ENG_EINVAL;
	case ENG_EXC_TRIANGLE:
		return isfinite(e->frequency) && e->frequency > 0 ? ENG_OK : ENG_EINVAL;
	case ENG_EXC_PULSE:
		return e->duration > 0 ? ENG_OK : ENG_EINVAL;
	case ENG_EXC_HARMONICS:
		if (!isfinite(e->frequency) || e->frequency <= 0 || e->nharmonics < 1 ||
		    e->nharmonics > ENG_RSP_MAX_HARMONICS)
			return ENG_EINVAL;
		for (int j = 0; j < e->nharmonics; j++)
			if (!isfinite(e->order[j]) || e->order[j] <= 0 ||
			    !isfinite(e->harmonic_amplitude[j]) || !isfinite(e->harmonic_phase[j]))
				return ENG_EINVAL;
		return ENG_OK;
	case ENG_EXC_SERIES:
		if (e->nsamples < 1 || !e->samples || !isfinite(e->sample_dt) || e->sample_dt <= 0)
			return ENG_EINVAL;
		for (int j = 0; j < e->nsamples; j++)
			if (!isfinite(e->samples[j]))
				return ENG_EINVAL;
		return ENG_OK;
	}
	return ENG_EINVAL;
}

double eng_exc_value(const eng_excitation *e, double t)
{
	double s = t - e->start;
	if (s < 0)
		return 0;
	if (e->kind != ENG_EXC_PULSE && e->kind != ENG_EXC_SERIES && e->duration > 0 && s > e->duration)
		return 0;
	switch (e->kind) {
	case ENG_EXC_SINE:
		return e->amplitude * sin(2 * M_PI * e->frequency * s + e->phase);
	case ENG_EXC_TRIANGLE: {
		double p = s * e->frequency; /* periods */
		p -= floor(p);
		/* 0 -> 1 at p = 1/4, -> -1 at 3/4, -> 0 at 1 */
		double v = p < 0.25 ? 4 * p : p < 0.75 ? 2 - 4 * p : 4 * p - 4;
		return e->amplitude * v;
	}
	case ENG_EXC_PULSE:
		return s < e->duration ? e->amplitude : 0;
	case ENG_EXC_HARMONICS: {
		double v = 0;
		for (int j = 0; j < e->nharmonics; j++)
			v += e->harmonic_amplitude[j] *
			     sin(2 * M_PI * e->order[j] * e->frequency * s + e->harmonic_phase[j]);
		return v;
	}
	case ENG_EXC_SERIES: {
		double x = s / e->sample_dt;
		int i = (int)floor(x);
		if (i >= e->nsamples - 1)
			return i == e->nsamples - 1 && x - i < 1e-12 ? e->samples[i] : 0;
		double w = x - i;
		return (1 - w) * e->samples[i] + w * e->samples[i + 1];
	}
	}
	return 0;
}

double eng_exc_bandwidth(const eng_excitation *e)
{
	switch (e->kind) {
	case ENG_EXC_SINE:
		return e->frequency;
	case ENG_EXC_TRIANGLE:
		return 9 * e->frequency;
	case ENG_EXC_PULSE:
		return 8 / e->duration;
	case ENG_EXC_HARMONICS: {
		double m = 0;
		for (int j = 0; j < e->nharmonics; j++)
			m = fmax(m, e->order[j] * e->frequency);
		return m;
	}
	case ENG_EXC_SERIES:
		return 0.5 / e->sample_dt;
	}
	return 1;
}

/* ---- Time response (eq. 2.29-2.30) ---------------------------------------------------- */

void eng_time_result_free(eng_time_result *r)
{
	if (!r)
		return;
	free(r->time_s);
	free(r->value);
	free(r);
}

/* Transfer functions already evaluated on earlier grids of one eng_rsp_time call: the decay
 * search doubles the period, the verification doubles the period and halves the step, so most
 * frequencies of a new grid were met before (every other one, or the lower half). */
typedef struct {
	double period; /* s: the grid is w_j = 2 pi j / period, j < nc */
	size_t nc;
	eng_cplx *H;
	unsigned stamp;
} grid_slot;

typedef struct {
	grid_slot slot[ENG_RSP_CACHE_GRIDS];
	unsigned clock;
	size_t evaluations; /* transfer functions evaluated (not found in a slot) */
} grid_cache;

typedef struct {
	const eng_rsp_system *s;
	eng_rsp_point in, out;
	eng_quantity q;
	const eng_excitation *exc;
	double t_end;
	double t_taper; /* s: the force goes on past t_end, tapered smoothly to 0 over t_taper */
	const eng_control *ctl;
	double *cum;	   /* series: integral of the samples up to each one (nsamples) */
	grid_cache *cache; /* may be NULL */
	/* the direct path of eq. 2.21 when both points are masters and q is a motion: the
	 * master indices and a workspace (order^2 + order values, order pivots) set up once per
	 * call instead of per frequency; ki < 0: every frequency through eng_rsp_frf */
	int ki, ko, order;
	eng_cplx *work;
	lapack_int *ipiv;
} conv_job;

static void grid_cache_free(grid_cache *c)
{
	for (int i = 0; i < ENG_RSP_CACHE_GRIDS; i++) {
		free(c->slot[i].H);
		c->slot[i].H = NULL;
	}
}

/* H at w_j = 2 pi j / period from a cached grid holding exactly that frequency: j period_k /
 * period is an integer below its nc (periods are exact doublings, so the test is exact up to
 * the rounding of the ratio). 1 when found. */
static int grid_cache_get(const grid_cache *c, double period, size_t j, eng_cplx *h)
{
	if (!c || j == 0)
		return 0;
	for (int i = 0; i < ENG_RSP_CACHE_GRIDS; i++) {
		const grid_slot *g = &c->slot[i];
		if (!g->H)
			continue;
		double x = (double)j * g->period / period, r = nearbyint(x);
		if (r >= 1 && r < (double)g->nc && fabs(x - r) <= 1e-12 * x) {
			*h = g->H[(size_t)r];
			return 1;
		}
	}
	return 0;
}

/* Keeps a copy of the grid (when it is small enough): into a free slot, over a grid it
 * contains (same or shorter period dividing it, narrower band), else over the oldest. A failed
 * allocation only loses the cache. */
static void grid_cache_put(grid_cache *c, double period, size_t nc, const eng_cplx *H)
{
	if (!c || nc > ENG_RSP_CACHE_POINTS)
		return;
	int pick = -1;
	for (int i = 0; i < ENG_RSP_CACHE_GRIDS && pick < 0; i++)
		if (!c->slot[i].H)
			pick = i;
	for (int i = 0; i < ENG_RSP_CACHE_GRIDS && pick < 0; i++) {
		const grid_slot *g = &c->slot[i];
		double ratio = period / g->period;
		if (ratio >= 1 && fabs(ratio - nearbyint(ratio)) <= 1e-12 * ratio &&
		    (double)(nc - 1) / period >= (double)(g->nc - 1) / g->period * (1 - 1e-12))
			pick = i;
	}
	if (pick < 0) {
		pick = 0;
		for (int i = 1; i < ENG_RSP_CACHE_GRIDS; i++)
			if (c->slot[i].stamp < c->slot[pick].stamp)
				pick = i;
	}
	grid_slot *g = &c->slot[pick];
	eng_cplx *nh = realloc(g->H, sizeof(eng_cplx) * nc);
	if (!nh) {
		free(g->H);
		memset(g, 0, sizeof *g);
		return;
	}
	memcpy(nh, H, sizeof(eng_cplx) * nc);
	g->H = nh;
	g->period = period;
	g->nc = nc;
	g->stamp = ++c->clock;
}

/* The triangle wave's integral over p periods' fraction, in periods (see eng_exc_value). */
static double tri_integral(double p)
{
	if (p < 0.25)
		return 2 * p * p;
	if (p < 0.75)
		return 2 * p - 2 * p * p - 0.25;
	return 2 * (1 - p) * (1 - p);
}

/* The exact integral of the excitation from 0 to t (full triangle periods integrate to 0). */
static double exc_integral(const conv_job *jb, double t)
{
	const eng_excitation *e = jb->exc;
	double s = t - e->start;
	if (s <= 0)
		return 0;
	if ((e->kind == ENG_EXC_PULSE || e->duration > 0) && e->kind != ENG_EXC_SERIES && s > e->duration)
		s = e->duration;
	switch (e->kind) {
	case ENG_EXC_SINE: {
		double w = 2 * M_PI * e->frequency;
		return e->amplitude * (cos(e->phase) - cos(w * s + e->phase)) / w;
	}
	case ENG_EXC_TRIANGLE: {
		double p = s * e->frequency;
		return e->amplitude * tri_integral(p - floor(p)) / e->frequency;
	}
	case ENG_EXC_PULSE:
		return e->amplitude * s;
	case ENG_EXC_HARMONICS: {
		double v = 0;
		for (int j = 0; j < e->nharmonics; j++) {
			double w = 2 * M_PI * e->order[j] * e->frequency;
			v += e->harmonic_amplitude[j] *
			     (cos(e->harmonic_phase[j]) - cos(w * s + e->harmonic_phase[j])) / w;
		}
		return v;
	}
	case ENG_EXC_SERIES: {
		double h = e->sample_dt, x = s / h;
		int n = e->nsamples;
		if (x >= n - 1)
			return jb->cum[n - 1];
		int i = (int)floor(x);
		double w = x - i, y0 = e->samples[i], y1 = e->samples[i + 1];
		return jb->cum[i] + h * (w * y0 + 0.5 * w * w * (y1 - y0));
	}
	}
	return 0;
}

/* One transfer function of the job at omega: eng_rsp_frf, or its eq. 2.21 branch on the
 * job's workspace (same factorisation, same errors, no allocation or master search). */
static int job_frf(const conv_job *jb, double omega, eng_cplx *h)
{
	if (jb->ki < 0)
		return eng_rsp_frf(jb->s, jb->in, jb->out, jb->q, omega, h);
	int order = jb->order, st;
	eng_cplx *a = jb->work, *x = jb->work + (size_t)order * (size_t)order;
	if (order == 1) {
		/* a 1x1 restrained matrix: H = 1 / D_g, no LAPACK call */
		if ((st = eng_chain_restrained(jb->s->chain, omega, jb->s->flags, a, NULL)))
			return st;
		if (!isfinite(creal(a[0])) || !isfinite(cimag(a[0])) || a[0] == 0)
			return ENG_ESING;
		*h = qty_factor(jb->q, omega) / a[0];
		return ENG_OK;
	}
	if ((st = dg_factor(jb->s, omega, order, a, jb->ipiv)))
		return st;
	for (int i = 0; i < order; i++)
		x[i] = i == jb->ki ? 1 : 0;
	if (LAPACKE_zgetrs(LAPACK_COL_MAJOR, 'N', order, 1, (lapack_complex_double *)a, order, jb->ipiv,
			   (lapack_complex_double *)x, order))
		return ENG_ELAPACK;
	*h = x[jb->ko] * qty_factor(jb->q, omega);
	return ENG_OK;
}

/* H(w_j) at w_j = 2 pi j / (N dt), j = 0..N/2. A zero-frequency singularity (a string held by
 * nothing) is the limit 0 for velocity and acceleration, an error otherwise. */
static int transfer_grid(const conv_job *jb, size_t N, double dt, eng_cplx *H)
{
	size_t nc = N / 2 + 1;
	double period = (double)N * dt;
	for (size_t j = 0; j < nc; j++) {
		int st;
		if ((j & 255) == 0 && (st = eng_control_check(jb->ctl)))
			return st;
		if (grid_cache_get(jb->cache, period, j, &H[j]))
			continue;
		double w = 2 * M_PI * (double)j / period;
		if (jb->cache)
			jb->cache->evaluations++;
		st = job_frf(jb, w, &H[j]);
		if (st == ENG_ESING && j == 0 &&
		    (jb->q == ENG_QTY_VELOCITY || jb->q == ENG_QTY_ACCELERATION)) {
			H[j] = 0;
			continue;
		}
		if (st == ENG_ESING && j > 0) {
			/* exactly on a pole of an element (undamped): step off by a relative 1e-9 */
			st = job_frf(jb, w * (1 + 1e-9), &H[j]);
		}
		if (st)
			return st;
	}
	grid_cache_put(jb->cache, period, nc, H);
	return ENG_OK;
}

/* The response on a transfer-function grid of N frequencies' period at step dt (band: its
 * Nyquist frequency 1 / (2 dt)), the force sampled sub times finer (step dt / sub, an FFT of
 * N sub samples, zero above the band: the trigonometric interpolation of the band-limited
 * response); y[i] = x(i * stride * dt / sub) for i < nout. */
static int convolve(const conv_job *jb, size_t N, double dt, size_t sub, size_t stride, int nout, double *y)
{
	int st = ENG_OK;
	size_t nc = N / 2 + 1, Nf = N * sub, ncf = Nf / 2 + 1;
	double h = dt / (double)sub;
	double *f = malloc(sizeof(double) * Nf);
	eng_cplx *F = malloc(sizeof(eng_cplx) * ncf), *H = malloc(sizeof(eng_cplx) * nc);
	if (!f || !F || !H) {
		st = ENG_ENOMEM;
		goto out;
	}
	/* the force over the window, then tapered to 0 (zero after the taper): causality makes
	 * the window's response independent of what the force does later, so the force goes on
	 * past t_end multiplied by cos^2 over t_taper (C1: no jump at t_end whose band-limited
	 * ringing would reach back into the window), and the zeros are the padding. Each sample
	 * is the exact average of the force over its cell [t - h/2, t + h/2] (from the force's
	 * integral), so that a jump (a pulse, a switch-on) costs O(h^2), not O(h); past t_end
	 * that average times the taper at the cell's centre */
	double Ilo = 0, t_stop = jb->t_end + jb->t_taper;
	for (size_t k = 0; k < Nf; k++) {
		double t = ((double)k + 0.5) * h, tm = (double)k * h;
		double Ihi = exc_integral(jb, fmin(t, t_stop));
		f[k] = (Ihi - Ilo) / h;
		if (tm > jb->t_end) {
			double c = tm < t_stop ? cos(0.5 * M_PI * (tm - jb->t_end) / jb->t_taper) : 0;
			f[k] *= c * c;
		}
		Ilo = Ihi;
	}
	if ((st = eng_fft_r2c(Nf, f, F)))
		goto out;
	if ((st = transfer_grid(jb, N, dt, H)))
		goto out;
	for (size_t j = 0; j < nc; j++)
		F[j] *= H[j]; /* eq. 2.29 */
	if (sub > 1 && N % 2 == 0)
		F[N / 2] *= 0.5; /* the band's Nyquist term, split between +-w as in its own c2r */
	for (size_t j = nc; j < ncf; j++)
		F[j] = 0; /* above the band */
	if ((st = eng_fft_c2r(Nf, F, f)))
		goto out;
	for (int i = 0; i < nout; i++)
		y[i] = (size_t)i * stride < Nf ? f[(size_t)i * stride] : 0;
out:
	free(f);
	free(F);
	free(H);
	return st;
}

/* The time after which the sampled impulse response stays below thr of its peak through the
 * first half of the period, or the period when it does not (not decayed: the caller doubles). */
static int impulse_decay(const conv_job *jb, size_t N, double dt, double thr, double *tdec)
{
	int st = ENG_OK;
	size_t nc = N / 2 + 1;
	eng_cplx *H = malloc(sizeof(eng_cplx) * nc);
	double *h = malloc(sizeof(double) * N);
	if (!H || !h) {
		st = ENG_ENOMEM;
		goto out;
	}
	if ((st = transfer_grid(jb, N, dt, H)) || (st = eng_fft_c2r(N, H, h)))
		goto out;
	double peak = 0;
	for (size_t k = 0; k < N; k++)
		peak = fmax(peak, fabs(h[k]));
	/* scan the first half only: the end of the period holds the acausal ringing of the
	 * band-limited onset at t = 0, not a slow decay */
	size_t last = N / 2;
	while (last > 0 && fabs(h[last - 1]) <= thr * peak)
		last--;
	*tdec = last < N / 2 ? (double)(last + 1) * dt : (double)N * dt;
out:
	free(H);
	free(h);
	return st;
}

/* ||a - b|| / ||b|| over n samples (0 when b is identically zero and a too). */
static double rel_rms(const double *a, const double *b, int n)
{
	double d = 0, r = 0;
	for (int i = 0; i < n; i++) {
		d += (a[i] - b[i]) * (a[i] - b[i]);
		r += b[i] * b[i];
	}
	if (r == 0)
		return d == 0 ? 0 : INFINITY;
	return sqrt(d / r);
}

/* The job's workspaces, set up once per call: the direct path's (when both points are masters
 * and q is a motion) and a series' running integral. ENG_OK or ENG_ENOMEM; jb's pointers are
 * freed by the caller either way. */
static int job_setup(conv_job *jb)
{
	const eng_excitation *exc = jb->exc;
	jb->ki = jb->ko = -1;
	if (jb->q != ENG_QTY_FORCE) {
		jb->ki = eng_rsp_master_index(jb->s->chain, jb->in);
		jb->ko = eng_rsp_master_index(jb->s->chain, jb->out);
		jb->order = eng_chain_order(jb->s->chain);
		if (jb->ki >= 0 && jb->ko >= 0 && jb->order >= 1) {
			size_t o = (size_t)jb->order;
			jb->work = malloc(sizeof(eng_cplx) * o * (o + 1));
			jb->ipiv = malloc(sizeof(lapack_int) * o);
			if (!jb->work || !jb->ipiv)
				return ENG_ENOMEM;
		} else {
			jb->ki = -1;
		}
	}
	if (exc->kind == ENG_EXC_SERIES) {
		if (!(jb->cum = malloc(sizeof(double) * (size_t)exc->nsamples)))
			return ENG_ENOMEM;
		jb->cum[0] = 0;
		for (int i = 1; i < exc->nsamples; i++)
			jb->cum[i] =
			    jb->cum[i - 1] + 0.5 * exc->sample_dt * (exc->samples[i - 1] + exc->samples[i]);
	}
	return ENG_OK;
}

/* The sampling of a time response: an FFT period of N transfer-function steps dt, the force
 * sampled sub times finer, the output every stride-th force step. */
typedef struct {
	size_t N, sub, stride;
	double dt;
} time_grid;

/* The first grid from the output step and the excitation's bandwidth bw, its period long
 * enough for the impulse response to decay below DECAY_SHARE tol (*tdec its decay time).
 * Errors: ENG_EMAXITER (the period outgrows maxn), those of impulse_decay. */
static int first_grid(const conv_job *jb, double dt_out, double bw, double tol, size_t maxn, time_grid *g,
		      double *tdec)
{
	int st = ENG_OK;
	/* force step: the output step, halved until its Nyquist frequency is 4x the bandwidth */
	double dt = dt_out;
	size_t stride = 1;
	while (0.5 / dt < 4 * bw && stride < ((size_t)1 << 20)) {
		dt *= 0.5;
		stride *= 2;
	}
	/* the band of the transfer functions: the force step doubled while the Nyquist frequency
	 * stays above BAND_FACTOR x the bandwidth (and a grid of the window fits), the force still
	 * sampled at its own step (convolve) */
	size_t sub = 1;
	while (0.25 / dt >= BAND_FACTOR * bw && 2 * jb->t_end / (2 * dt) >= MIN_BAND_SAMPLES &&
	       sub < ((size_t)1 << 20)) {
		dt *= 2;
		sub *= 2;
	}
	/* period: long enough for the impulse response to decay (wrap-around below tol) */
	size_t N = eng_fft_good_size((size_t)ceil(2 * jb->t_end / dt) + 16);
	*tdec = 0;
	for (;;) {
		if (N * sub > maxn) {
			st = ENG_EMAXITER;
			goto out;
		}
		if ((st = impulse_decay(jb, N, dt, DECAY_SHARE * tol, tdec)))
			goto out;
		if (*tdec < (double)N * dt)
			break;
		N = eng_fft_good_size(2 * N);
	}
	/* the period: at least the window plus the decay time, and preferably the decay grid's
	 * halved m times, so that the base grid and the doubled period's check are all frequencies
	 * the decay search evaluated (the cache); the verification below still checks it */
	size_t need = (size_t)ceil((jb->t_end + jb->t_taper + *tdec) / dt) + 16;
	while (N % 2 == 0 && N / 2 >= need)
		N /= 2;
	if (N < need)
		N = eng_fft_good_size(need);
	*g = (time_grid){.N = N, .sub = sub, .stride = stride, .dt = dt};
out:
	return st;
}

/* Verifies the response y0 on grid g against a doubled period (yp) and a halved step (ys),
 * refining g until both changes are within tol; on ENG_OK ys holds the finer of the last pair,
 * *ep and *es the changes, g the coarser grid. Errors: ENG_EMAXITER (ENG_RSP_MAX_DOUBLINGS or
 * maxn reached), those of convolve. */
static int converge(const conv_job *jb, time_grid *g, size_t maxn, double tol, int nout, double *y0, double *yp,
		    double *ys, double *ep, double *es)
{
	int st = ENG_OK, it;
	*ep = *es = INFINITY;
	for (it = 0; it < ENG_RSP_MAX_DOUBLINGS; it++) {
		if (2 * g->N * g->sub > maxn) {
			st = ENG_EMAXITER;
			goto out;
		}
		/* verification: doubled period (same step), halved step (same period) */
		if ((st = convolve(jb, 2 * g->N, g->dt, g->sub, g->stride, nout, yp)))
			goto out;
		if ((st = convolve(jb, 2 * g->N, 0.5 * g->dt, g->sub, 2 * g->stride, nout, ys)))
			goto out;
		*ep = rel_rms(y0, yp, nout);
		*es = rel_rms(y0, ys, nout);
		eng_control_progress(jb->ctl, 0.2 + 0.8 * (it + 1) / ENG_RSP_MAX_DOUBLINGS);
		if (*ep <= tol && *es <= tol)
			break;
		if (*ep > tol && *es > tol) {
			g->N *= 4;
			g->dt *= 0.5;
			g->stride *= 2;
			if (g->N * g->sub > maxn) {
				st = ENG_EMAXITER;
				goto out;
			}
			if ((st = convolve(jb, g->N, g->dt, g->sub, g->stride, nout, y0)))
				goto out;
		} else if (*ep > tol) {
			g->N *= 2;
			memcpy(y0, yp, sizeof(double) * (size_t)nout);
		} else {
			g->N *= 2;
			g->dt *= 0.5;
			g->stride *= 2;
			memcpy(y0, ys, sizeof(double) * (size_t)nout);
		}
	}
	if (it == ENG_RSP_MAX_DOUBLINGS)
		st = ENG_EMAXITER;
out:
	return st;
}

int eng_rsp_time(const eng_rsp_system *s, eng_rsp_point in, eng_rsp_point out, eng_quantity q,
		 const eng_excitation *exc, const eng_time_params *p, const eng_control *ctl,
		 eng_time_result **res)
{
	int st = ENG_OK;
	double *y0 = NULL, *yp = NULL, *ys = NULL;
	eng_time_result *r = NULL;
	if (!res)
		return ENG_EINVAL;
	*res = NULL;
	if (!s || !s->chain || !p || !isfinite(p->t_end) || p->t_end <= 0 || !isfinite(p->dt) ||
	    !isfinite(p->tol) || eng_exc_check(exc) || !point_ok(s->chain, in) || !point_ok(s->chain, out))
		return ENG_EINVAL;
	double tol = p->tol > 0 ? p->tol : 1e-3;
	size_t maxn = p->max_fft ? p->max_fft : ENG_RSP_MAX_FFT;
	if (maxn > ENG_RSP_MAX_FFT)
		maxn = ENG_RSP_MAX_FFT;
	double bw = eng_exc_bandwidth(exc);
	double dt_out = p->dt > 0 ? p->dt : fmin(p->t_end / OUT_POINTS, 1.0 / (STEPS_PER_PERIOD * bw));
	double nout_d = floor(p->t_end / dt_out * (1 + 1e-12)) + 1;
	if (nout_d > (double)maxn)
		return ENG_ERANGE;
	int nout = (int)nout_d;
	grid_cache cache;
	memset(&cache, 0, sizeof cache);
	conv_job jb = {.s = s, .in = in, .out = out, .q = q, .exc = exc, .t_end = p->t_end, .ctl = ctl};
	jb.t_taper = fmin(TAPER_PERIODS / bw, p->t_end);
	jb.cache = &cache;
	time_grid g;
	double tdec, ep, es;
	if ((st = job_setup(&jb)) || (st = first_grid(&jb, dt_out, bw, tol, maxn, &g, &tdec)))
		goto out;
	eng_control_progress(ctl, 0.2);
	y0 = malloc(sizeof(double) * (size_t)nout);
	yp = malloc(sizeof(double) * (size_t)nout);
	ys = malloc(sizeof(double) * (size_t)nout);
	r = calloc(1, sizeof *r);
	if (!y0 || !yp || !ys || !r) {
		st = ENG_ENOMEM;
		goto out;
	}
	if (g.N * g.sub > maxn) {
		st = ENG_EMAXITER;
		goto out;
	}
	if ((st = convolve(&jb, g.N, g.dt, g.sub, g.stride, nout, y0)) ||
	    (st = converge(&jb, &g, maxn, tol, nout, y0, yp, ys, &ep, &es)))
		goto out;
	r->n = nout;
	r->time_s = malloc(sizeof(double) * (size_t)nout);
	if (!r->time_s) {
		st = ENG_ENOMEM;
		goto out;
	}
	for (int i = 0; i < nout; i++)
		r->time_s[i] = i * dt_out;
	/* the result: the finer of the last pair (step halved), err_step the change from the
	 * coarser one (its error estimate, a bound of the finer's for a converging band) */
	r->value = ys;
	ys = NULL;
	r->dt = dt_out;
	r->dt_fft = 0.5 * g.dt;
	r->dt_force = 0.5 * g.dt / (double)g.sub;
	r->nfft = 2 * g.N;
	r->period = (double)g.N * g.dt;
	r->df_hz = 1.0 / r->period;
	r->decay_time = tdec;
	r->err_period = ep;
	r->err_step = es;
	r->frf_evaluations = cache.evaluations;
	*res = r;
	r = NULL;
	eng_control_progress(ctl, 1);
out:
	grid_cache_free(&cache);
	free(jb.cum);
	free(jb.work);
	free(jb.ipiv);
	free(y0);
	free(yp);
	free(ys);
	eng_time_result_free(r);
	return st;
}

/* ---- Force identification (eq. 2.34) -------------------------------------------------- */

int eng_rsp_displacement_from(eng_quantity q, int n, double dt, const double *in, double *out)
{
	if (n < 1 || !in || !out || !isfinite(dt) || dt <= 0)
		return ENG_EINVAL;
	if (q == ENG_QTY_DISPLACEMENT) {
		if (out != in)
			memmove(out, in, sizeof(double) * (size_t)n);
		return ENG_OK;
	}
	if (q == ENG_QTY_VELOCITY) {
		double x = 0, v0 = in[0];
		out[0] = 0;
		for (int k = 1; k < n; k++) {
			double v1 = in[k];
			x += 0.5 * dt * (v0 + v1);
			out[k] = x;
			v0 = v1;
		}
		return ENG_OK;
	}
	if (q == ENG_QTY_ACCELERATION) {
		double x = 0, v = 0, a0 = in[0];
		out[0] = 0;
		for (int k = 1; k < n; k++) {
			double a1 = in[k];
			x += dt * v + 0.25 * dt * dt * (a0 + a1);
			v += 0.5 * dt * (a0 + a1);
			out[k] = x;
			a0 = a1;
		}
		return ENG_OK;
	}
	return ENG_EINVAL;
}

int eng_rsp_identify_forces(const eng_rsp_system *s, int npts, const eng_rsp_point *pts, eng_quantity q,
			    int n, double dt, const double *const *x, const eng_control *ctl,
			    double *const *f)
{
	if (!s || !s->chain || npts < 1 || !pts || n < 2 || !isfinite(dt) || dt <= 0 || !x || !f ||
	    (q != ENG_QTY_DISPLACEMENT && q != ENG_QTY_VELOCITY && q != ENG_QTY_ACCELERATION))
		return ENG_EINVAL;
	int order = eng_chain_order(s->chain);
	if (order != npts)
		return ENG_EINVAL;
	int st = ENG_OK;
	int *k = malloc(sizeof(int) * (size_t)npts);
	size_t N = eng_fft_good_size(2 * (size_t)n), nc = N / 2 + 1;
	double *buf = calloc(N, sizeof(double));
	eng_cplx *X = malloc(sizeof(eng_cplx) * nc * (size_t)npts);
	eng_cplx *D = malloc(sizeof(eng_cplx) * (size_t)npts * (size_t)npts);
	eng_cplx *xv = malloc(sizeof(eng_cplx) * (size_t)npts);
	if (!k || !buf || !X || !D || !xv) {
		st = ENG_ENOMEM;
		goto out;
	}
	for (int i = 0; i < npts; i++) {
		k[i] = eng_rsp_master_index(s->chain, pts[i]);
		for (int j = 0; j < i; j++)
			if (k[j] == k[i])
				k[i] = -1;
		if (k[i] < 0 || !x[i] || !f[i]) {
			st = ENG_EINVAL;
			goto out;
		}
		for (int t = 0; t < n; t++)
			if (!isfinite(x[i][t])) {
				st = ENG_EINVAL;
				goto out;
			}
		if ((st = eng_rsp_displacement_from(q, n, dt, x[i], buf)))
			goto out;
		for (size_t t = (size_t)n; t < N; t++)
			buf[t] = 0;
		if ((st = eng_fft_r2c(N, buf, X + (size_t)i * nc)))
			goto out;
	}
	for (size_t j = 0; j < nc; j++) {
		if ((j & 255) == 0 && (st = eng_control_check(ctl)))
			goto out;
		double w = 2 * M_PI * (double)j / ((double)N * dt);
		if ((st = eng_chain_restrained(s->chain, w, s->flags, D, NULL)))
			goto out;
		for (int i = 0; i < npts; i++)
			xv[i] = X[(size_t)i * nc + j];
		for (int i = 0; i < npts; i++) {
			eng_cplx acc = 0;
			for (int m = 0; m < npts; m++)
				acc += D[k[i] + k[m] * order] * xv[m];
			X[(size_t)i * nc + j] = acc; /* eq. 2.20: F = D_g X, in place */
		}
	}
	for (int i = 0; i < npts; i++) {
		if ((st = eng_fft_c2r(N, X + (size_t)i * nc, buf)))
			goto out;
		memcpy(f[i], buf, sizeof(double) * (size_t)n);
	}
out:
	free(k);
	free(buf);
	free(X);
	free(D);
	free(xv);
	return st;
}
