/* tests/engine/test_response.c: frequency response (eq. 2.21), the FFT time response
 * (eq. 2.29-2.30) against an independent HHT integration of a fine-mesh FEM (fem_bar.h), and
 * force identification (eq. 2.34), on the Table 3.1 string (cases/axial-string-table-3-1.json). */
#include <stdlib.h>
#include <string.h>

#include "bar.h"
#include "check.h"
#include "fem_bar.h"
#include "response.h"

#define IN 0.0254

/* Table 3.1: outer radii 6, 4, 2.5, 3, 4, 4.5, 5.5 in, inner 1.4 in, lengths in m. */
static const double T31_RO[7] = {6.0, 4.0, 2.5, 3.0, 4.0, 4.5, 5.5};
static const double T31_L[7] = {5, 5, 200, 200, 50, 40, 30};
static eng_section secs[7];

static eng_model table31(double gamma, double top_damping)
{
	eng_material mat = {210e9, 81e9, 7800, 0.3, 0.5};
	for (int i = 0; i < 7; i++) {
		memset(&secs[i], 0, sizeof secs[i]);
		secs[i].length = T31_L[i];
		secs[i].outer_diameter = 2 * T31_RO[i] * IN;
		secs[i].inner_diameter = 2 * 1.4 * IN;
		secs[i].material = mat;
	}
	eng_model m;
	memset(&m, 0, sizeof m);
	m.nsections = 7;
	m.sections = secs;
	m.top.axial = (eng_end1){0, 23765, 1e7, top_damping};
	m.top.torsional = (eng_end1){0, 2000, 400, 8000};
	m.damping.model = gamma > 0 ? ENG_DAMP_VISCOUS : ENG_DAMP_NONE;
	m.damping.coefficient = gamma;
	return m;
}

/* The same string as FEM segments (axial or torsional properties). */
static int fem_of(const eng_model *m, eng_field f, double h, fem_bar *fb)
{
	fem_seg seg[16];
	for (int i = 0; i < m->nsections; i++) {
		const eng_section *s = &m->sections[i];
		double ro = s->outer_diameter / 2, ri = s->inner_diameter / 2;
		double A = M_PI * (ro * ro - ri * ri), J = M_PI / 2 * (pow(ro, 4) - pow(ri, 4));
		double c = m->damping.model == ENG_DAMP_VISCOUS ? m->damping.coefficient : 0;
		if (f == ENG_FIELD_AXIAL)
			seg[i] = (fem_seg){FEM_SEG_BAR,
					   s->length,
					   s->material.youngs_modulus * A,
					   s->material.density * A,
					   c,
					   0,
					   0};
		else
			seg[i] = (fem_seg){FEM_SEG_BAR,
					   s->length,
					   s->material.shear_modulus * J,
					   s->material.density * J,
					   c * J / A,
					   0,
					   0};
	}
	const eng_end1 *t = f == ENG_FIELD_AXIAL ? &m->top.axial : &m->top.torsional;
	return fem_bar_build(fb, seg, m->nsections, h, t->mass, t->stiffness, t->damping,
			     f == ENG_FIELD_AXIAL ? m->bit.mass : m->bit.inertia);
}

/* ---- 1. FRF peaks at the natural frequencies (light damping) ------------------------------ */
static double bit_mag(const eng_rsp_system *s, eng_rsp_point b, double fhz)
{
	eng_cplx h = 0;
	eng_rsp_frf(s, b, b, ENG_QTY_DISPLACEMENT, 2 * M_PI * fhz, &h);
	return cabs(h);
}

/* golden-section maximisation of |H| on [a, b] (test-side, independent of shock.c's Brent) */
static double golden_max(const eng_rsp_system *s, eng_rsp_point p, double a, double b)
{
	const double g = 0.6180339887498949;
	double x1 = b - g * (b - a), x2 = a + g * (b - a);
	double f1 = bit_mag(s, p, x1), f2 = bit_mag(s, p, x2);
	for (int i = 0; i < 80 && b - a > 1e-9 * b; i++) {
		if (f1 > f2) {
			b = x2;
			x2 = x1;
			f2 = f1;
			x1 = b - g * (b - a);
			f1 = bit_mag(s, p, x1);
		} else {
			a = x1;
			x1 = x2;
			f1 = f2;
			x2 = a + g * (b - a);
			f2 = bit_mag(s, p, x2);
		}
	}
	return 0.5 * (a + b);
}

/* Peaks of the bit receptance of field f on a grid of step df from f0 to f1, each refined by
 * golden section, against the modal analysis of the same (lightly damped) string. */
static void peaks_case(const char *name, eng_model *m, eng_field f, int nmodes, double f0, double f1,
		       double df)
{
	eng_modal_params mp = {nmodes, f1, 5, 1e-10};
	eng_modal_result *mr = NULL;
	int st = eng_modal_bar(m, f, &mp, NULL, &mr);
	CHECK(st == 0 && mr && mr->nmodes == nmodes, "%s: modal analysis (st %d)", name, st);
	if (st || !mr)
		return;
	eng_chain *c = NULL;
	st = eng_bar_chain_alloc(m, f, NULL, 0, NULL, 0, &c, NULL);
	eng_rsp_system s = eng_rsp_bar_system(c, m, f);
	eng_rsp_point bit = {eng_chain_nnodes(c) - 1, 0};
	int npk = 0;
	double pk[16];
	double prev2 = 0, prev = bit_mag(&s, bit, f0);
	for (double x = f0 + df; x < f1 && npk < 16; x += df) {
		double v = bit_mag(&s, bit, x);
		if (prev > prev2 && prev > v && x > f0 + 2 * df)
			pk[npk++] = golden_max(&s, bit, x - 2 * df, x);
		prev2 = prev;
		prev = v;
	}
	CHECK(npk == nmodes, "%s: %d peaks of the bit receptance below %g Hz (got %d)", name, nmodes, f1,
	      npk);
	/* 0.5 %: the bound. With this damping the peak of |H| sits within 1e-6 of the
	 * undamped frequency, except the torsional mode on the soft 400 N m/rad table spring,
	 * whose damper (80 N m s/rad) still moves the peak by ~0.2 %: a failure means a wrong FRF */
	for (int i = 0; i < npk && i < mr->nmodes; i++) {
		char nm[96];
		snprintf(nm, sizeof nm, "%s: FRF peak %d at the natural frequency (0.5 %%)", name, i + 1);
		CHECK_REL(pk[i], mr->modes[i].frequency_hz, 5e-3, nm);
	}
	eng_modal_result_free(mr);
	eng_chain_free(c);
}

static void test_peaks(void)
{
	/* light damping: gamma = 0.5 N s/m2 and a 400 N s/m hook damper (1 % of the thesis') */
	eng_model m = table31(0.5, 400);
	peaks_case("axial", &m, ENG_FIELD_AXIAL, 7, 0.05, 29.0, 0.005);
	/* torsional (Table 3.3 string): rotary-table damper 80 N m s/rad (1 % of the thesis') */
	m.top.torsional.damping = 80;
	peaks_case("torsional", &m, ENG_FIELD_TORSIONAL, 7, 0.01, 16.5, 0.001);
}

/* ---- 2. FRF against the FEM harmonic solution; reciprocity; quantities -------------------- */
static void test_frf_fem(void)
{
	eng_model m = table31(100, 40000);
	double at[2] = {10.0, 300.0};
	int mn[2];
	eng_chain *c = NULL;
	int st = eng_bar_chain_alloc(&m, ENG_FIELD_AXIAL, at, 2, NULL, 0, &c, mn);
	CHECK(st == 0, "chain with masters at 10 m and 300 m");
	if (st)
		return;
	eng_rsp_system s = eng_rsp_bar_system(c, &m, ENG_FIELD_AXIAL);
	eng_rsp_point bit = {eng_chain_nnodes(c) - 1, 0}, p10 = {mn[0], 0}, p300 = {mn[1], 0};
	fem_bar fb;
	fem_of(&m, ENG_FIELD_AXIAL, 0.25, &fb);
	int nb = fb.nn - 1, n10 = fem_bar_node(&fb, 10.0), n300 = fem_bar_node(&fb, 300.0);
	double complex *u = malloc(sizeof(double complex) * (size_t)fb.nn);
	const double fr[3] = {0.4137, 2.385, 9.71};
	for (int i = 0; i < 3; i++) {
		double w = 2 * M_PI * fr[i];
		fem_bar_harmonic(&fb, w, nb, u);
		eng_cplx hb, h10, f10, f300, a10;
		eng_rsp_frf(&s, bit, bit, ENG_QTY_DISPLACEMENT, w, &hb);
		eng_rsp_frf(&s, bit, p10, ENG_QTY_DISPLACEMENT, w, &h10);
		eng_rsp_frf(&s, bit, p10, ENG_QTY_ACCELERATION, w, &a10);
		st = eng_rsp_frf(&s, bit, p10, ENG_QTY_FORCE, w, &f10);
		eng_rsp_frf(&s, bit, p300, ENG_QTY_FORCE, w, &f300);
		double complex t10 = fem_bar_harmonic_tension_top(&fb, n10, w, u);
		double complex t300 = fem_bar_harmonic_tension_top(&fb, n300, w, u);
		char nm[96];
		/* 1e-4: the FEM (0.25 m, mixed mass) is accurate to ~(kh)^4 ~ 1e-8 here; 1e-4 leaves
		 * room for the nodal force recovery of the FEM, O(h^2) */
		snprintf(nm, sizeof nm, "|H_bit,bit| at %.4g Hz vs FEM (1e-4)", fr[i]);
		CHECK_REL(cabs(hb), cabs(u[nb]), 1e-4, nm);
		snprintf(nm, sizeof nm, "H_10m,bit at %.4g Hz vs FEM (complex, 1e-4)", fr[i]);
		CHECK_REL(cabs(h10 - u[n10]) + cabs(u[n10]), cabs(u[n10]), 1e-4, nm);
		snprintf(nm, sizeof nm, "acceleration = -w^2 displacement at %.4g Hz", fr[i]);
		CHECK_REL(cabs(a10 + w * w * h10) + cabs(a10), cabs(a10), 1e-12, nm);
		snprintf(nm, sizeof nm, "tension at 10 m per unit bit force at %.4g Hz vs FEM (1e-4)", fr[i]);
		CHECK(st == 0, "internal force FRF status %d", st);
		CHECK_REL(cabs(f10 - t10) + cabs(t10), cabs(t10), 1e-4, nm);
		snprintf(nm, sizeof nm, "tension at 300 m per unit bit force at %.4g Hz vs FEM (1e-4)",
			 fr[i]);
		CHECK_REL(cabs(f300 - t300) + cabs(t300), cabs(t300), 1e-4, nm);
		/* reciprocity of a symmetric D_g (Maxwell-Betti): H_10,bit = H_bit,10 */
		eng_cplx hr;
		eng_rsp_frf(&s, p10, bit, ENG_QTY_DISPLACEMENT, w, &hr);
		snprintf(nm, sizeof nm, "reciprocity H_10,bit = H_bit,10 at %.4g Hz (1e-10)", fr[i]);
		CHECK_REL(cabs(hr - h10) + cabs(h10), cabs(h10), 1e-10, nm);
	}
	/* statics: a bit force F puts the whole string below any point in tension F */
	eng_cplx fs;
	eng_rsp_frf(&s, bit, p300, ENG_QTY_FORCE, 1e-6, &fs);
	CHECK_REL(creal(fs), 1.0, 1e-6, "static tension at 300 m per unit bit force");
	/* the matrix form agrees with the single-entry form */
	int order = eng_chain_order(c);
	eng_cplx H[9], h;
	st = eng_rsp_frf_matrix(&s, 2 * M_PI * 3.3, H);
	eng_rsp_frf(&s, p10, p300, ENG_QTY_DISPLACEMENT, 2 * M_PI * 3.3, &h);
	int k10 = eng_rsp_master_index(c, p10), k300 = eng_rsp_master_index(c, p300);
	CHECK(st == 0 && order == 3 && k10 >= 0 && k300 >= 0, "FRF matrix of order 3 (st %d order %d)", st,
	      order);
	if (st == 0 && order == 3)
		CHECK_REL(cabs(H[k300 + k10 * order] - h) + cabs(h), cabs(h), 1e-12,
			  "H matrix entry = eng_rsp_frf");
	free(u);
	fem_bar_free(&fb);
	eng_chain_free(c);
}

/* ---- 3. Time response by FFT against HHT on the fine-mesh FEM (Fig. 3.4) ------------------- */
typedef struct {
	const eng_excitation *exc;
} load_ctx;

static double load_fn(void *ctx, double t)
{
	const load_ctx *l = ctx;
	return eng_exc_value(l->exc, t);
}

typedef struct {
	int node, every, n;
	double *y;
	int want_tension; /* 0: displacement of node; 1: tension at the top of element node */
} obs_ctx;

static void obs_fn(void *ctx, int step, double t, const fem_bar *f, const double *u, const double *v,
		   const double *a)
{
	obs_ctx *o = ctx;
	if (step % o->every)
		return;
	int i = step / o->every;
	if (i < o->n)
		o->y[i] = o->want_tension ? fem_bar_tension_top(f, o->node, u, v, a) : u[o->node];
}

static double rms_diff(const double *a, const double *b, int n)
{
	double d = 0, r = 0;
	for (int i = 0; i < n; i++) {
		d += (a[i] - b[i]) * (a[i] - b[i]);
		r += b[i] * b[i];
	}
	return sqrt(d / r);
}

/* the response at the bit (displacement), or the tension at 10 m (force_at_10m) */
static void time_case(const char *name, const eng_excitation *exc, double t_end, int force_at_10m)
{
	eng_model m = table31(100, 40000); /* gamma = 100 N s/m2, frequency-independent (Fig. 3.4) */
	eng_chain *c = NULL;
	double at10 = 10.0;
	int n10 = -1;
	int st = eng_bar_chain_alloc(&m, ENG_FIELD_AXIAL, &at10, 1, NULL, 0, &c, &n10);
	eng_rsp_system s = eng_rsp_bar_system(c, &m, ENG_FIELD_AXIAL);
	eng_rsp_point bit = {eng_chain_nnodes(c) - 1, 0}, p10 = {n10, 0};
	eng_time_params tp = {t_end, 0.005, 1e-3, 0};
	eng_time_result *r = NULL;
	double t0 = eng_now();
	st = eng_rsp_time(&s, bit, force_at_10m ? p10 : bit,
			  force_at_10m ? ENG_QTY_FORCE : ENG_QTY_DISPLACEMENT, exc, &tp, NULL, &r);
	double t1 = eng_now();
	CHECK(st == 0 && r, "%s: FFT time response (st %d: %s)", name, st, eng_strerror(st));
	if (st || !r) {
		eng_chain_free(c);
		return;
	}
	printf("# %s: FFT n=%zu dt=%.4g s df=%.4g Hz period %.1f s decay %.1f s err_period %.1e err_step "
	       "%.1e (%.2f s)\n",
	       name, r->nfft, r->dt_fft, r->df_hz, r->period, r->decay_time, r->err_period, r->err_step,
	       t1 - t0);
	CHECK(r->period >= t_end + r->decay_time && r->err_period <= 1e-3 && r->err_step <= 1e-3,
	      "%s: steps verified (period %.1f s >= window + decay, doubling changes < 1e-3)", name,
	      r->period);
	/* the reference: HHT (alpha = -0.05, a little numerical damping of the mesh's highest
	 * modes) on a 0.5 m mesh at 0.5 ms. Its errors: dispersion ~(kh)^4, period error
	 * ~(w dt)^2/12 ~ 1e-5 at the 3 Hz that dominate, 3e-4 at 20 Hz, so a 2 % RMS bound (the issue's)
	 * tests the FFT method, not the reference. */
	fem_bar fb;
	fem_of(&m, ENG_FIELD_AXIAL, 0.5, &fb);
	double dt = 0.0005;
	int every = (int)lround(tp.dt / dt), nsteps = (r->n - 1) * every;
	obs_ctx o = {force_at_10m ? fem_bar_node(&fb, 10.0) : fb.nn - 1, every, r->n,
		     calloc((size_t)r->n, sizeof(double)), force_at_10m};
	load_ctx l = {exc};
	t0 = eng_now();
	fem_bar_hht(&fb, -0.05, dt, nsteps, fb.nn - 1, load_fn, &l, obs_fn, &o);
	t1 = eng_now();
	double e = rms_diff(r->value, o.y, r->n);
	printf("# %s: HHT reference %d steps on %d nodes (%.2f s); RMS difference %.3e\n", name, nsteps,
	       fb.nn, t1 - t0, e);
	CHECK(e < 0.02, "%s: %s by FFT vs HHT FEM within 2 %% RMS (%.3e)", name,
	      force_at_10m ? "tension at 10 m" : "bit displacement", e);
	free(o.y);
	fem_bar_free(&fb);
	eng_time_result_free(r);
	eng_chain_free(c);
}

static void test_time(void)
{
	eng_excitation sine = {.kind = ENG_EXC_SINE, .amplitude = 1e4, .frequency = 2.385};
	time_case("sine 10 kN 2.385 Hz", &sine, 20.0, 0);
	eng_excitation tri = {.kind = ENG_EXC_TRIANGLE, .amplitude = 1e4, .frequency = 1.7};
	time_case("triangle 10 kN 1.7 Hz", &tri, 20.0, 0);
	eng_excitation harm = {.kind = ENG_EXC_HARMONICS,
			       .frequency = 100.0 / 60,
			       .nharmonics = 2,
			       .order = {3, 6},
			       .harmonic_amplitude = {8e3, 2e3}};
	time_case("tricone 3x and 6x of 100 rpm", &harm, 10.0, 0);
	time_case("sine 10 kN 2.385 Hz, internal force", &sine, 10.0, 1);
	/* a rectangular pulse: discontinuous, the hardest case for sampling */
	eng_excitation pulse = {.kind = ENG_EXC_PULSE, .amplitude = 1e4, .start = 0.3, .duration = 0.5};
	time_case("rectangular pulse 10 kN 0.5 s", &pulse, 10.0, 0);

	/* a given time series (linear between samples): 4 s of a deterministic multi-tone
	 * signal at 20 ms, ending at zero */
	static double series[201];
	for (int i = 0; i < 201; i++) {
		double t = 0.02 * i;
		series[i] = 8e3 * sin(M_PI * t / 4) *
			    (sin(2 * M_PI * 1.37 * t) + 0.5 * sin(2 * M_PI * 4.71 * t + 0.3));
	}
	eng_excitation ser = {.kind = ENG_EXC_SERIES, .nsamples = 201, .samples = series, .sample_dt = 0.02};
	time_case("given series 4 s at 20 ms", &ser, 10.0, 0);

	/* undamped: the impulse response never decays, so no period avoids the wrap-around;
	 * the engine must say so rather than return an aliased answer */
	eng_model m = table31(0, 0);
	eng_chain *c = NULL;
	eng_bar_chain_alloc(&m, ENG_FIELD_AXIAL, NULL, 0, NULL, 0, &c, NULL);
	eng_rsp_system s = eng_rsp_bar_system(c, &m, ENG_FIELD_AXIAL);
	eng_rsp_point bit = {eng_chain_nnodes(c) - 1, 0};
	eng_time_params tp = {5.0, 0.01, 1e-3, (size_t)1 << 16};
	eng_time_result *r = NULL;
	int st = eng_rsp_time(&s, bit, bit, ENG_QTY_DISPLACEMENT, &sine, &tp, NULL, &r);
	CHECK(st == ENG_EMAXITER && !r, "undamped string: time response reports non-convergence (st %d)", st);
	eng_chain_free(c);
}

/* ---- 2a. accuracy, band and causality of the FFT response ---------------------------------- */

/* The HHT FEM response at the bit on a mesh h with step dt (a divisor of `every` steps per
 * output sample), n samples into y. */
static void fem_bit(const eng_model *m, const eng_excitation *exc, double h, double dt, int every, int n,
		    double *y)
{
	fem_bar fb;
	fem_of(m, ENG_FIELD_AXIAL, h, &fb);
	obs_ctx o = {fb.nn - 1, every, n, y, 0};
	load_ctx l = {exc};
	fem_bar_hht(&fb, -0.05, dt, (n - 1) * every, fb.nn - 1, load_fn, &l, obs_fn, &o);
	fem_bar_free(&fb);
}

static void test_time_accuracy(void)
{
	eng_model m = table31(100, 40000);
	eng_chain *c = NULL;
	eng_bar_chain_alloc(&m, ENG_FIELD_AXIAL, NULL, 0, NULL, 0, &c, NULL);
	eng_rsp_system s = eng_rsp_bar_system(c, &m, ENG_FIELD_AXIAL);
	eng_rsp_point bit = {eng_chain_nnodes(c) - 1, 0};
	eng_excitation sine = {.kind = ENG_EXC_SINE, .amplitude = 2e4, .frequency = 2.385};
	eng_time_params tp = {10.0, 0.002, 1e-3, 0};
	eng_time_result *r = NULL;
	int st = eng_rsp_time(&s, bit, bit, ENG_QTY_DISPLACEMENT, &sine, &tp, NULL, &r);
	CHECK(st == 0 && r, "accuracy case: FFT time response (st %d)", st);
	if (st || !r) {
		eng_chain_free(c);
		return;
	}
	/* the grids: the force step divides the output step and the transfer functions' step by
	 * powers of 2; the band of the result (step halved once after the first band of 8x the
	 * 2.385 Hz bandwidth) is at least 16x the bandwidth */
	double q1 = log2(r->dt / r->dt_force), q2 = log2(r->dt_fft / r->dt_force);
	CHECK(fabs(q1 - nearbyint(q1)) < 1e-9 && q1 >= 0 && fabs(q2 - nearbyint(q2)) < 1e-9 && q2 >= 0 &&
		  0.5 / r->dt_fft >= 16 * 2.385,
	      "FFT grids: output %g ms = 2^%.0f force steps, band step %g ms = 2^%.0f, band %.1f Hz",
	      1e3 * r->dt, q1, 1e3 * r->dt_fft, q2, 0.5 / r->dt_fft);
	/* every frequency once: the result's grid (nfft/2 + 1) plus the odd frequencies of the
	 * doubled period's check over the coarser band (a quarter of nfft), when no doubling of
	 * the period was needed; 2x the grid bounds it with margin, and fails without the reuse */
	CHECK(r->frf_evaluations <= 2 * (r->nfft / 2 + 1),
	      "FFT transfer functions evaluated once each (%zu for a grid of %zu)", r->frf_evaluations,
	      r->nfft / 2 + 1);
	/* against the FEM, independent: on 1 m and 2 m meshes at 0.25 and 0.5 ms (errors ~(w dt)^2
	 * and ~(kh)^4, falling ~3x per halving), |FFT - FEM_1| <= err(FFT) + err(FEM_1), with
	 * err(FFT) <= err_step (the result is the finer of the step pair) and err(FEM_1) <=
	 * |FEM_1 - FEM_2| (about half of it for a 3x convergence): a bound 30x tighter than tol */
	int n = r->n;
	double *y1 = calloc((size_t)n, sizeof(double)), *y2 = calloc((size_t)n, sizeof(double));
	fem_bit(&m, &sine, 1.0, 0.00025, 8, n, y1);
	fem_bit(&m, &sine, 2.0, 0.0005, 4, n, y2);
	double e1 = rms_diff(r->value, y1, n), e12 = rms_diff(y2, y1, n);
	CHECK(e1 <= 1e-3 && e1 <= r->err_step + e12,
	      "FFT vs FEM (1 m, 0.25 ms): %.2e <= tol and <= err_step %.1e + |FEM_1 - FEM_2| %.1e", e1,
	      r->err_step, e12);
	free(y1);
	free(y2);
	eng_time_result_free(r);

	/* causality: a force still on at the window's end (a step at 0.3 s) gives over [0, 5 s]
	 * the response that a 10 s window gives over its first 5 s; a force cut at t_end would
	 * ring back into the window's end through the band limit. Each is within tol of the
	 * truth, so 2 tol bounds the whole window, and the last 0.5 s too (RMS of the response
	 * there is larger than its window's, so the same relative bound is looser) */
	eng_excitation step = {.kind = ENG_EXC_PULSE, .amplitude = 1e4, .start = 0.3, .duration = 100};
	eng_time_params t5 = {5.0, 0.002, 1e-3, 0}, t10 = {10.0, 0.002, 1e-3, 0};
	eng_time_result *r5 = NULL, *r10 = NULL;
	st = eng_rsp_time(&s, bit, bit, ENG_QTY_DISPLACEMENT, &step, &t5, NULL, &r5);
	int st2 = eng_rsp_time(&s, bit, bit, ENG_QTY_DISPLACEMENT, &step, &t10, NULL, &r10);
	CHECK(st == 0 && st2 == 0 && r5 && r10 && r10->n >= r5->n,
	      "step force: windows of 5 s and 10 s (st %d %d)", st, st2);
	if (!st && !st2 && r5 && r10 && r10->n >= r5->n) {
		double ew = rms_diff(r5->value, r10->value, r5->n);
		int k0 = r5->n - 250;
		double ee = rms_diff(r5->value + k0, r10->value + k0, r5->n - k0);
		CHECK(ew <= 2e-3 && ee <= 2e-3,
		      "step force: the 5 s window matches the 10 s one (RMS %.1e, last 0.5 s %.1e)", ew, ee);
		/* and within the two results' own error estimates (each the finer of its step pair) */
		CHECK(ew <= r5->err_step + r10->err_step,
		      "step force: windows agree within their estimates (%.1e <= %.1e + %.1e)", ew,
		      r5->err_step, r10->err_step);
	}
	eng_time_result_free(r5);
	eng_time_result_free(r10);
	eng_chain_free(c);
}

/* ---- 2b. torsional FRF and frequency-dependent damping against the FEM -------------------- */
static void test_frf_torsion_sw(void)
{
	eng_model m = table31(100, 40000);
	double at = 10.0;
	int n10;
	eng_chain *c = NULL;
	eng_bar_chain_alloc(&m, ENG_FIELD_TORSIONAL, &at, 1, NULL, 0, &c, &n10);
	eng_rsp_system s = eng_rsp_bar_system(c, &m, ENG_FIELD_TORSIONAL);
	eng_rsp_point bit = {eng_chain_nnodes(c) - 1, 0}, p10 = {n10, 0};
	fem_bar fb;
	fem_of(&m, ENG_FIELD_TORSIONAL, 0.25, &fb);
	int nb = fb.nn - 1, f10 = fem_bar_node(&fb, 10.0);
	double complex *u = malloc(sizeof(double complex) * (size_t)fb.nn);
	double w = 2 * M_PI * 1.3;
	fem_bar_harmonic(&fb, w, nb, u);
	eng_cplx ha, ht;
	eng_rsp_frf(&s, bit, bit, ENG_QTY_DISPLACEMENT, w, &ha);
	eng_rsp_frf(&s, bit, p10, ENG_QTY_FORCE, w, &ht);
	/* transmitted torque = minus the FEM's "tension" (the torque the string above applies) */
	double complex tt = -fem_bar_harmonic_tension_top(&fb, f10, w, u);
	CHECK_REL(cabs(ha - u[nb]) + cabs(u[nb]), cabs(u[nb]), 1e-4,
		  "torsional bit receptance at 1.3 Hz vs FEM (1e-4)");
	CHECK_REL(cabs(ht - tt) + cabs(tt), cabs(tt), 1e-4,
		  "transmitted torque at 10 m at 1.3 Hz vs FEM (1e-4)");
	eng_cplx t0;
	eng_rsp_frf(&s, bit, p10, ENG_QTY_FORCE, 1e-6, &t0);
	CHECK_REL(creal(t0), -1.0, 1e-6, "static: a bit torque T is carried as a transmitted torque -T");
	free(u);
	fem_bar_free(&fb);
	eng_chain_free(c);

	/* Squire-Whitehouse (eq. 3.4-3.6) with k_gamma = 2 in 1200 kg/m3, 20 cP mud: at one
	 * frequency the damping is a constant per section, so the harmonic FEM with those
	 * constants (computed here from eq. 3.4-3.5) is an exact reference */
	eng_model ms = table31(0, 40000);
	ms.damping.model = ENG_DAMP_SQUIRE_WHITEHOUSE;
	ms.damping.k_gamma = 2;
	ms.mud = (eng_mud){1, 1200, 0.02, 1.0};
	eng_bar_chain_alloc(&ms, ENG_FIELD_AXIAL, NULL, 0, NULL, 0, &c, NULL);
	s = eng_rsp_bar_system(c, &ms, ENG_FIELD_AXIAL);
	bit.node = eng_chain_nnodes(c) - 1;
	const double fr[2] = {3.1, 11.7};
	for (int k = 0; k < 2; k++) {
		double wk = 2 * M_PI * fr[k];
		fem_seg seg[7];
		for (int i = 0; i < 7; i++) {
			double ro = ms.sections[i].outer_diameter / 2, ri = ms.sections[i].inner_diameter / 2;
			double A = M_PI * (ro * ro - ri * ri);
			double gr = M_PI * M_PI * 0.3 * 0.3 * ro * ro * 1200 * wk * 2;
			double gv = M_PI * (ri + ro) * sqrt(2 * wk * 1200 * 0.02);
			seg[i] =
			    (fem_seg){FEM_SEG_BAR, ms.sections[i].length, 210e9 * A, 7800 * A, gr + gv, 0, 0};
		}
		fem_bar fs;
		fem_bar_build(&fs, seg, 7, 0.25, 23765, 1e7, 40000, 0);
		double complex *us = malloc(sizeof(double complex) * (size_t)fs.nn);
		fem_bar_harmonic(&fs, wk, fs.nn - 1, us);
		eng_cplx h;
		eng_rsp_frf(&s, bit, bit, ENG_QTY_DISPLACEMENT, wk, &h);
		char nm[96];
		snprintf(nm, sizeof nm, "Squire-Whitehouse bit receptance at %.3g Hz vs FEM (1e-4)", fr[k]);
		CHECK_REL(cabs(h - us[fs.nn - 1]) + cabs(us[fs.nn - 1]), cabs(us[fs.nn - 1]), 1e-4, nm);
		free(us);
		fem_bar_free(&fs);
	}
	eng_chain_free(c);
}

/* ---- 4. Force identification (eq. 2.34) from FEM motion ----------------------------------- */
static void test_identify(void)
{
	eng_model m = table31(100, 40000);
	eng_chain *c = NULL;
	eng_bar_chain_alloc(&m, ENG_FIELD_AXIAL, NULL, 0, NULL, 0, &c, NULL);
	eng_rsp_system s = eng_rsp_bar_system(c, &m, ENG_FIELD_AXIAL);
	eng_rsp_point bit = {eng_chain_nnodes(c) - 1, 0};
	/* a half-sine bit force pulse of 0.4 s; the motion recorded for 45 s, by then at rest (the
	 * impulse response is below 1e-4 of its peak after ~27 s, see the time cases) */
	double T = 45, dt = 0.0005, dto = 0.002;
	int every = 4, n = (int)lround(T / dto) + 1;
	eng_excitation pulse = {
	    .kind = ENG_EXC_SINE, .amplitude = 5e4, .frequency = 1.25, .start = 0.5, .duration = 0.4};
	fem_bar fb;
	fem_of(&m, ENG_FIELD_AXIAL, 0.5, &fb);
	obs_ctx o = {fb.nn - 1, every, n, calloc((size_t)n, sizeof(double)), 0};
	load_ctx l = {&pulse};
	fem_bar_hht(&fb, -0.05, dt, (n - 1) * every, fb.nn - 1, load_fn, &l, obs_fn, &o);
	double *f = calloc((size_t)n, sizeof(double)), *ft = calloc((size_t)n, sizeof(double));
	for (int i = 0; i < n; i++)
		ft[i] = eng_exc_value(&pulse, i * dto);
	const double *xs[1] = {o.y};
	double *fs[1] = {f};
	int st = eng_rsp_identify_forces(&s, 1, &bit, ENG_QTY_DISPLACEMENT, n, dto, xs, NULL, fs);
	CHECK(st == 0, "force identification runs (st %d)", st);
	double e = rms_diff(f, ft, n);
	/* 3 %: the identified force is D_g X, a stiffness times a 2 ms-sampled record: the FEM's
	 * time-step error and the sampling of the pulse's kinks dominate */
	CHECK(e < 0.03, "bit force identified from the bit motion (eq. 2.34) within 3 %% RMS (%.3e)", e);
	free(o.y);
	free(f);
	free(ft);
	fem_bar_free(&fb);
	eng_chain_free(c);
}

int main(void)
{
	test_peaks();
	test_frf_fem();
	test_frf_torsion_sw();
	test_time();
	test_time_accuracy();
	test_identify();
	return check_done();
}
