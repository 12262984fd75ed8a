/* tests/engine/test_surface.c: the bit from surface measurements (sec. 3.2.6, eq. 3.9-3.11).
 * Surface signals are generated from a known bit force (torque) by the independent fine-mesh
 * FEM with HHT integration (fem_bar.h) on the Table 3.1 string with the sensor at 10 m
 * (Fig. 3.1b); the identified bit force and displacement are compared with the truth. */
#include <stdlib.h>
#include <string.h>

#include "bar.h"
#include "check.h"
#include "fft.h"
#include "fem_bar.h"
#include "response.h"

#define IN 0.0254

static const double T31_RO[7] = {6.0, 4.0, 2.5, 3.0, 4.0, 4.5, 5.5};
static const double T31_L[7] = {5, 5, 200, 200, 50, 40, 30};
static eng_section secs[7];

static eng_model table31(void)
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
	m.top.axial = (eng_end1){0, 23765, 1e7, 40000};
	m.top.torsional = (eng_end1){0, 2000, 400, 8000};
	m.damping.model = ENG_DAMP_VISCOUS;
	m.damping.coefficient = 100; /* N s/m2, frequency-independent as in sec. 3.2.6 */
	return m;
}

static int fem_of(const eng_model *m, eng_field f, double h, fem_bar *fb)
{
	fem_seg seg[16];
	for (int i = 0; i < m->nsections; i++) {
		const eng_section *s = &m->sections[i];
		double ro = s->outer_diameter / 2, ri = s->inner_diameter / 2;
		double A = M_PI * (ro * ro - ri * ri), J = M_PI / 2 * (pow(ro, 4) - pow(ri, 4));
		double c = m->damping.coefficient;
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
	return fem_bar_build(fb, seg, m->nsections, h, t->mass, t->stiffness, t->damping, 0);
}

typedef struct {
	const eng_excitation *exc;
} load_ctx;

static double load_fn(void *ctx, double t)
{
	return eng_exc_value(((const load_ctx *)ctx)->exc, t);
}

/* records at the sensor (element below node ns) and at the bit */
typedef struct {
	int ns, every, n;
	double *force, *disp, *acc, *bit_disp;
} rec_ctx;

static void rec_fn(void *ctx, int step, double t, const fem_bar *f, const double *u, const double *v,
		   const double *a)
{
	rec_ctx *r = ctx;
	if (step % r->every)
		return;
	int i = step / r->every;
	if (i >= r->n)
		return;
	r->force[i] = fem_bar_tension_top(f, r->ns, u, v, a);
	r->disp[i] = u[r->ns];
	r->acc[i] = a[r->ns];
	r->bit_disp[i] = u[f->nn - 1];
}

static double rms_rel(const double *a, const double *b, int n, int demean)
{
	double ma = 0, mb = 0;
	if (demean) {
		for (int i = 0; i < n; i++) {
			ma += a[i] / n;
			mb += b[i] / n;
		}
	}
	double d = 0, r = 0;
	for (int i = 0; i < n; i++) {
		d += (a[i] - ma - b[i] + mb) * (a[i] - ma - b[i] + mb);
		r += (b[i] - mb) * (b[i] - mb);
	}
	return sqrt(d / r);
}

static void surface_case(const char *name, eng_field field, const eng_excitation *exc, double T)
{
	eng_model m = table31();
	const double sensor = 10.0, dt = 0.00025, dto = 0.001;
	int every = 4, n = (int)lround(T / dto) + 1;
	fem_bar fb;
	fem_of(&m, field, 0.5, &fb);
	int ns = fem_bar_node(&fb, sensor);
	rec_ctx rc = {ns,
		      every,
		      n,
		      calloc((size_t)n, 8),
		      calloc((size_t)n, 8),
		      calloc((size_t)n, 8),
		      calloc((size_t)n, 8)};
	load_ctx l = {exc};
	fem_bar_hht(&fb, -0.05, dt, (n - 1) * every, fb.nn - 1, load_fn, &l, rec_fn, &rc);
	if (field == ENG_FIELD_TORSIONAL) /* the transmitted torque is minus the FEM's "tension" */
		for (int i = 0; i < n; i++)
			rc.force[i] = -rc.force[i];
	double *ftrue = calloc((size_t)n, 8);
	for (int i = 0; i < n; i++)
		ftrue[i] = eng_exc_value(exc, i * dto);

	eng_chain *below = NULL;
	int st = eng_surface_bar_chain_alloc(&m, field, sensor, &below);
	CHECK(st == 0, "%s: chain below the sensor (st %d)", name, st);
	if (st)
		goto out;
	/* compare over the record minus its last 0.5 s: the bit state at t needs the sensor data
	 * up to t + 0.1 s (the wave's travel time from the bit, 520 m / 5190 m/s), and the data
	 * after the record's end are unknown (zero-padded) */
	int nc = n - (int)lround(0.5 / dto);
	for (int mk = 0; mk < 2; mk++) {
		eng_surface_signals sg = {n, dto, rc.force, mk ? rc.acc : rc.disp,
					  mk ? ENG_QTY_ACCELERATION : ENG_QTY_DISPLACEMENT};
		eng_surface_result *r = NULL;
		st = eng_surface_identify(below, field, &sg, NULL, &r);
		CHECK(st == 0 && r, "%s from %s: identification runs (st %d)", name,
		      mk ? "acceleration" : "displacement", st);
		if (st || !r)
			continue;
		double ef = rms_rel(r->bit_force, ftrue, nc, 0);
		double ex = rms_rel(r->bit_displacement, rc.bit_disp, nc, 0);
		/* 2 %: the FEM reference is accurate to ~1e-4 (mesh) and ~1e-4 (HHT step) at the
		 * frequencies present; the force is a difference of large terms (D_g X), so its error
		 * is set by the 1 ms sampling of the records near the excitation's kinks */
		CHECK(ef < 0.02, "%s from %s: bit %s within 2 %% RMS (%.2e)", name,
		      mk ? "acceleration" : "displacement", field == ENG_FIELD_AXIAL ? "force" : "torque",
		      ef);
		CHECK(ex < 0.02, "%s from %s: bit %s within 2 %% RMS (%.2e)", name,
		      mk ? "acceleration" : "displacement",
		      field == ENG_FIELD_AXIAL ? "displacement" : "angle", ex);
		eng_surface_result_free(r);
	}
out:
	eng_chain_free(below);
	fem_bar_free(&fb);
	free(rc.force);
	free(rc.disp);
	free(rc.acc);
	free(rc.bit_disp);
	free(ftrue);
}

/* The interpolated A..D (eng_surface_coef_build) against exact evaluation at every bin of a
 * 1000 s record at 10 ms (100 001 bins, 1 mHz apart: a log's grid, where 1 / tau is ~10 Hz): each entry's largest error over the band must be within
 * the checked bound the build reports, and that bound within the tolerance asked (the test of
 * the error bound against dense exact evaluation). */
static void coef_case(const char *name, const eng_model *m, eng_field field, double sensor)
{
	eng_chain *below = NULL;
	eng_surface_coef c;
	memset(&c, 0, sizeof c);
	int st = eng_surface_bar_chain_alloc(m, field, sensor, &below);
	CHECK(st == 0, "%s: chain (st %d)", name, st);
	if (st)
		return;
	size_t n = 100001;
	double dw = 2 * M_PI / (200000 * 0.01), tol = 1e-7;
	st = eng_surface_coef_build(below, dw, n, tol, NULL, &c);
	CHECK(st == 0, "%s: coefficients built (st %d)", name, st);
	if (st)
		goto out;
	double worst[4] = {0, 0, 0, 0};
	for (size_t j = 0; j < n && !st; j++) {
		eng_cplx ex[4], ip[4];
		st = eng_surface_coef_exact(below, dw * (double)j, ex);
		eng_surface_coef_at(&c, j, ip);
		for (int e = 0; e < 4; e++)
			worst[e] = fmax(worst[e], cabs(ip[e] - ex[e]));
	}
	CHECK(st == 0, "%s: exact evaluation at every bin (st %d)", name, st);
	CHECK(c.step >= 8 && c.evaluations < n / 4, "%s: %zu exact evaluations for %zu bins (step %zu)", name,
	      c.evaluations, n, c.step);
	for (int e = 0; e < 4; e++) {
		CHECK(worst[e] <= c.err[e] && c.err[e] <= tol * c.scale[e],
		      "%s: %c interpolated within its checked bound (error %.2e <= bound %.2e <= tol %.2e)",
		      name, "ABCD"[e], worst[e], c.err[e], tol * c.scale[e]);
	}
out:
	eng_surface_coef_free(&c);
	eng_chain_free(below);
}

/* eq. 3.10-3.11 through the interpolated A..D against the same with A..D exact at every bin
 * (dense, computed here): |dY_j| <= err_A |X_j| + err_B |F_j| at every bin, so by Parseval
 * and Minkowski ||dx_b|| <= err_A ||x_m|| + err_B ||f_m|| over the padded record (and the
 * same with err_C, err_D for the force): the tolerance of the comparison, from the bound. */
static void dense_case(const char *name, eng_field field)
{
	eng_model m = table31();
	eng_chain *below = NULL;
	int n = 100000;
	double dt = 0.01;
	size_t N = eng_fft_good_size(2 * (size_t)n), nc = N / 2 + 1;
	double *f = calloc(N, sizeof(double)), *x = calloc(N, sizeof(double)), *y = calloc(N, sizeof(double));
	eng_cplx *F = malloc(sizeof(eng_cplx) * nc), *X = malloc(sizeof(eng_cplx) * nc),
		 *Y = malloc(sizeof(eng_cplx) * nc);
	eng_surface_result *r = NULL;
	double sg = field == ENG_FIELD_AXIAL ? -1.0 : 1.0, nf = 0, nx = 0;
	/* records with a broad band: two tones, a chirp and a step in the force */
	for (int i = 0; i < n; i++) {
		double t = i * dt;
		x[i] = 1e-3 * sin(2 * M_PI * 2.385 * t) + 2e-5 * sin(2 * M_PI * (5 + 0.02 * t) * t);
		f[i] = 8e3 * sin(2 * M_PI * 3.6 * t + 0.7) + (t > 300 ? 2e3 : 0);
		nf += f[i] * f[i];
		nx += x[i] * x[i];
	}
	int st = eng_surface_bar_chain_alloc(&m, field, 10.0, &below);
	eng_surface_signals sgn = {n, dt, f, x, ENG_QTY_DISPLACEMENT};
	if (!st)
		st = eng_surface_identify(below, field, &sgn, NULL, &r);
	CHECK(st == 0 && r, "%s: identification (st %d)", name, st);
	if (st || !r)
		goto out;
	for (int i = 0; i < n; i++)
		y[i] = sg * f[i];
	eng_fft_r2c(N, y, F);
	eng_fft_r2c(N, x, X);
	for (size_t j = 0; j < nc && !st; j++) {
		eng_cplx T[4];
		st = eng_surface_coef_exact(below, 2 * M_PI * (double)j / ((double)N * dt), T);
		Y[j] = T[0] * X[j] + T[1] * F[j];
		F[j] = T[2] * X[j] + T[3] * F[j];
	}
	eng_fft_c2r(N, Y, y);
	eng_fft_c2r(N, F, f);
	double dx = 0, df = 0, rx = 0, rf = 0;
	for (int i = 0; i < n; i++) {
		dx += pow(r->bit_displacement[i] - y[i], 2);
		df += pow(r->bit_force[i] - f[i], 2);
		rx += y[i] * y[i];
		rf += f[i] * f[i];
	}
	double bx = r->coef_error[0] * sqrt(nx) + r->coef_error[1] * sqrt(nf);
	double bf = r->coef_error[2] * sqrt(nx) + r->coef_error[3] * sqrt(nf);
	CHECK(r->coef_step > 1 && r->frf_evaluations < nc / 4,
	      "%s: %zu exact evaluations for %zu bins (step %zu)", name, r->frf_evaluations, nc, r->coef_step);
	CHECK(sqrt(dx) <= bx && sqrt(df) <= bf,
	      "%s: bit motion and force as with exact A..D at every bin, within the bound (%.2e <= %.2e, "
	      "%.2e <= %.2e; relative %.1e, %.1e)",
	      name, sqrt(dx), bx, sqrt(df), bf, sqrt(dx / rx), sqrt(df / rf));
out:
	eng_surface_result_free(r);
	eng_chain_free(below);
	free(f);
	free(x);
	free(y);
	free(F);
	free(X);
	free(Y);
}

int main(void)
{
	/* Fig. 3.5 (sine) and Fig. 3.6 (triangle) bit forces */
	eng_excitation sine = {.kind = ENG_EXC_SINE, .amplitude = 2e4, .frequency = 2.385};
	surface_case("axial sine 20 kN", ENG_FIELD_AXIAL, &sine, 10.0);
	eng_excitation tri = {.kind = ENG_EXC_TRIANGLE, .amplitude = 2e4, .frequency = 1.7};
	surface_case("axial triangle 20 kN", ENG_FIELD_AXIAL, &tri, 10.0);
	/* torsional: a 1 kN m torque at 1.3 Hz, between the 2nd and 3rd natural frequencies */
	eng_excitation tq = {.kind = ENG_EXC_SINE, .amplitude = 1e3, .frequency = 1.3};
	surface_case("torsional sine 1 kN m", ENG_FIELD_TORSIONAL, &tq, 10.0);
	/* and a triangle torque (the torsional Fig. 3.6): its odd harmonics up to the 9th (12 Hz)
	 * lie past the 3rd torsional mode */
	eng_excitation tqt = {.kind = ENG_EXC_TRIANGLE, .amplitude = 1e3, .frequency = 1.3};
	surface_case("torsional triangle 1 kN m", ENG_FIELD_TORSIONAL, &tqt, 10.0);

	/* the interpolated A..D against dense exact evaluation: damped (viscous), undamped (the
	 * clamped-clamped poles of D_g on the real axis cancel in A..D) and a string with a shock
	 * sub (spring and dashpot) and a mass below the sensor */
	eng_model md = table31();
	coef_case("A..D axial, viscous damping", &md, ENG_FIELD_AXIAL, 10.0);
	coef_case("A..D torsional, viscous damping", &md, ENG_FIELD_TORSIONAL, 10.0);
	md.damping.model = ENG_DAMP_NONE;
	coef_case("A..D axial, undamped", &md, ENG_FIELD_AXIAL, 10.0);
	eng_model mc = table31();
	eng_component comps[2] = {
	    {.type = ENG_COMP_SHOCK_SUB, .at = 480, .stiffness = 1.4e7, .damping = 800,
	     .torsional_stiffness = 1e5, .torsional_damping = 10},
	    {.type = ENG_COMP_MASS, .at = 500, .mass = 500}};
	mc.ncomponents = 2;
	mc.components = comps;
	coef_case("A..D axial, shock sub and mass", &mc, ENG_FIELD_AXIAL, 10.0);
	dense_case("interpolated vs dense, axial", ENG_FIELD_AXIAL);
	dense_case("interpolated vs dense, torsional", ENG_FIELD_TORSIONAL);

	/* guards: a sensor at the bit has nothing below it */
	eng_model m = table31();
	eng_chain *c = NULL;
	CHECK(eng_surface_bar_chain_alloc(&m, ENG_FIELD_AXIAL, eng_model_length(&m), &c) == ENG_EINVAL && !c,
	      "a sensor at the bit is rejected");
	return check_done();
}
