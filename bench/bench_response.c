/* bench/bench_response.c: (1) the time response by FFT (eq. 2.29-2.30) of the Table 3.1 string
 * to a Fig. 3.5 sine bit force against the direct time integration baseline (the fine-mesh FEM
 * with HHT-alpha of tests/engine/fem_bar.h) at the same accuracy, both measured in this run;
 * (2) identify.surface (eq. 3.9-3.11) of a 10^6-sample log end to end through the api, with the
 * speed of the CSV parser (api/logfile.c) in MB/s. Prints the times, the ratio and the targets. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "api.h"
#include "bar.h"
#include "fft.h"
#include "engine/fem_bar.h"
#include "logfile.h"
#include "response.h"

#define IN 0.0254

static eng_section secs[7];

static eng_model table31(void)
{
	static const double ro[7] = {6.0, 4.0, 2.5, 3.0, 4.0, 4.5, 5.5},
			    len[7] = {5, 5, 200, 200, 50, 40, 30};
	eng_material steel = {210e9, 81e9, 7800, 0.3, 0.5};
	for (int i = 0; i < 7; i++)
		secs[i] = (eng_section){.length = len[i],
					.outer_diameter = 2 * ro[i] * IN,
					.inner_diameter = 2.8 * IN,
					.material = steel};
	eng_model m;
	memset(&m, 0, sizeof m);
	m.nsections = 7;
	m.sections = secs;
	m.top.axial = (eng_end1){0, 23765, 1e7, 40000};
	m.damping.model = ENG_DAMP_VISCOUS;
	m.damping.coefficient = 100;
	return m;
}

/* ---- (1) FFT against time integration ------------------------------------------------------ */
#define T_END	10.0
#define DT_OUT	0.002
#define REF_TOL 1e-6 /* the reference: the FFT converged 1000 times tighter */

static double load_fn(void *ctx, double t)
{
	return eng_exc_value(ctx, t);
}

typedef struct {
	int every, n;
	double *y;
} obs_ctx;

static void obs_fn(void *ctx, int step, double t, const fem_bar *f, const double *u, const double *v,
		   const double *a)
{
	obs_ctx *o = ctx;
	(void)t, (void)v, (void)a;
	if (step % o->every == 0 && step / o->every < o->n)
		o->y[step / o->every] = u[f->nn - 1];
}

static double rms_rel(const double *a, const double *b, int n)
{
	double d = 0, r = 0;
	for (int i = 0; i < n; i++) {
		d += (a[i] - b[i]) * (a[i] - b[i]);
		r += b[i] * b[i];
	}
	return sqrt(d / r);
}

/* The FFT response; seconds of the best of `reps` runs, *out: new result of the last. */
static double fft_run(const eng_model *m, const eng_excitation *e, double tol, int reps,
		      eng_time_result **out)
{
	eng_chain *c = NULL;
	double best = 1e30;
	*out = NULL;
	if (eng_bar_chain_alloc(m, ENG_FIELD_AXIAL, NULL, 0, NULL, 0, &c, NULL) != 0)
		return -1;
	eng_rsp_system s = eng_rsp_bar_system(c, m, ENG_FIELD_AXIAL);
	eng_rsp_point bit = {eng_chain_nnodes(c) - 1, 0};
	eng_time_params p = {T_END, DT_OUT, tol, 0};
	for (int r = 0; r < reps; r++) {
		eng_time_result_free(*out);
		*out = NULL;
		double t0 = eng_now();
		int st = eng_rsp_time(&s, bit, bit, ENG_QTY_DISPLACEMENT, e, &p, NULL, out);
		double t = eng_now() - t0;
		if (st) {
			fprintf(stderr, "eng_rsp_time: %s\n", eng_strerror(st));
			best = -1;
			break;
		}
		best = fmin(best, t);
	}
	eng_chain_free(c);
	return best;
}

/* The FEM response on a mesh of h with step dt (a divisor of DT_OUT); seconds, y[] written. */
static double fem_run(const eng_model *m, const eng_excitation *e, double h, int substeps, double *y, int n)
{
	fem_seg seg[7];
	for (int i = 0; i < m->nsections; i++) {
		const eng_section *s = &m->sections[i];
		double A = M_PI / 4 * (pow(s->outer_diameter, 2) - pow(s->inner_diameter, 2));
		seg[i] = (fem_seg){FEM_SEG_BAR,
				   s->length,
				   s->material.youngs_modulus * A,
				   s->material.density * A,
				   m->damping.coefficient,
				   0,
				   0};
	}
	double t0 = eng_now();
	fem_bar fb;
	fem_bar_build(&fb, seg, m->nsections, h, m->top.axial.mass, m->top.axial.stiffness,
		      m->top.axial.damping, 0);
	obs_ctx o = {substeps, n, y};
	fem_bar_hht(&fb, -0.05, DT_OUT / substeps, (n - 1) * substeps, fb.nn - 1, load_fn, (void *)e, obs_fn,
		    &o);
	fem_bar_free(&fb);
	return eng_now() - t0;
}

static void bench_time(const char *name, const eng_excitation *exc)
{
	eng_model m = table31();
	eng_time_result *ref = NULL, *r = NULL;
	const double tol = 1e-3;
	if (fft_run(&m, exc, REF_TOL, 1, &ref) < 0 || !ref)
		return;
	double t_fft = fft_run(&m, exc, tol, 5, &r);
	if (t_fft < 0 || !r || r->n != ref->n) {
		eng_time_result_free(ref);
		eng_time_result_free(r);
		return;
	}
	int n = r->n;
	double e_fft = rms_rel(r->value, ref->value, n);
	/* the FEM at the same accuracy: the coarsest of a ladder of meshes and steps (refined
	 * together by sqrt 2 per rung, so that a rung overshoots the target error by at most
	 * ~1.6x: HHT is second order in the step, the mixed mass fourth order in the mesh) whose
	 * error against the reference is within (a) the FFT's tolerance, (b) the FFT's actual
	 * error; the ladder stops once a run exceeds 4 s. Runs under 0.2 s: the best of 3 */
	double t_tol = -1, e_tol = 0, t_act = -1, e_act = 0, last = 0, t_below = -1, e_below = 0;
	double *y = calloc((size_t)n, sizeof(double));
	printf("response.time, Table 3.1 string, %s at the bit, %g s at %g ms (%d samples):\n", name, T_END,
	       1e3 * DT_OUT, n);
	printf("  FFT   tol %.0e, nfft %zu (band %.1f Hz, force step %g ms), %zu transfer functions:\n"
	       "        estimated change %.1e (period doubled) %.1e (step halved); error %.2e against\n"
	       "        the reference (the FFT at tol %.0e), %10.2f ms\n",
	       tol, r->nfft, 0.5 / r->dt_fft, 1e3 * r->dt_force, r->frf_evaluations, r->err_period,
	       r->err_step, e_fft, REF_TOL, 1e3 * t_fft);
	for (int i = 0; i <= 12 && t_act < 0 && last < 4.0; i++) {
		double h = 8 / pow(M_SQRT2, i);
		int sub = (int)lround(pow(M_SQRT2, i));
		double t = fem_run(&m, exc, h, sub, y, n);
		for (int k = 1; k < 3 && t < 0.2; k++)
			t = fmin(t, fem_run(&m, exc, h, sub, y, n));
		double e = rms_rel(y, ref->value, n);
		last = t;
		printf("  FEM   HHT h = %-5.3g m, dt = %-6.3g ms: error %.2e, %10.2f ms\n", h,
		       1e3 * DT_OUT / sub, e, 1e3 * t);
		if (e <= tol && t_tol < 0)
			t_tol = t, e_tol = e;
		if (e <= e_fft && t_act < 0)
			t_act = t, e_act = e;
		else if (t_act < 0)
			t_below = t, e_below = e;
	}
	if (t_tol > 0)
		printf("  ratio FEM / FFT at the FFT's tolerance (FEM error %.1e <= %.0e): %.2fx (target >= "
		       "20x)\n",
		       e_tol, tol, t_tol / t_fft);
	if (t_act > 0)
		printf("  ratio FEM / FFT at the FFT's actual error (FEM error %.1e <= %.1e): %.2fx (target "
		       ">= 20x)\n",
		       e_act, e_fft, t_act / t_fft);
	if (t_act > 0 && t_below > 0)
		printf("  (a lower bound: the rung before it, FEM error %.1e > %.1e, is %.2fx slower)\n",
		       e_below, e_fft, t_below / t_fft);
	if (t_act <= 0)
		printf("  ratio FEM / FFT at the FFT's actual error %.1e: > %.2fx (the ladder stopped at "
		       "%.1f s)\n",
		       e_fft, last / t_fft, last);
	free(y);
	eng_time_result_free(ref);
	eng_time_result_free(r);
}

/* ---- (2) a 10^6-sample log ---------------------------------------------------------------- */
#define LOG_ROWS 1000000
#define LOG_DT	 0.001

static void bench_log(void)
{
	char dir[] = "/tmp/drilldyn-bench-XXXXXX", path[512];
	if (!mkdtemp(dir))
		return;
	const char *id = "log1e6";
	snprintf(path, sizeof path, "%s/%s", dir, id);
	FILE *f = fopen(path, "w");
	if (!f)
		return;
	fputs("time,hookload,disp\n", f);
	/* surface records of a string bouncing at 2.385 Hz and 3 x 1.2 Hz with a slow drift */
	for (int i = 0; i < LOG_ROWS; i++) {
		double t = i * LOG_DT;
		double x = 1e-3 * sin(2 * M_PI * 2.385 * t) + 4e-4 * sin(2 * M_PI * 3.6 * t + 0.3);
		double F = 8e3 * sin(2 * M_PI * 2.385 * t + 0.7) + 3e3 * sin(2 * M_PI * 3.6 * t);
		fprintf(f, "%.3f,%.6f,%.9e\n", t, F, x);
	}
	fclose(f);
	struct stat sb;
	stat(path, &sb);
	double mb = (double)sb.st_size / 1e6;
	api_log_info info;
	api_error err;
	memset(&err, 0, sizeof err);
	double t0 = eng_now();
	int rc = api_log_scan(path, &info, &err);
	double t_scan = eng_now() - t0;
	if (rc == 0)
		api_log_info_free(&info);
	const char *names[3] = {"time", "hookload", "disp"};
	double *data[3] = {NULL, NULL, NULL};
	size_t nrows = 0;
	t0 = eng_now();
	int rc2 = api_log_read_columns(path, 3, names, NULL, 0, data, &nrows, NULL, &err);
	double t_read = eng_now() - t0;
	/* the engine's share: eq. 3.10-3.11 on the columns just read */
	double t_eng = -1;
	eng_model m = table31();
	m.top.axial = (eng_end1){0, 0, 0, 0};
	eng_chain *below = NULL;
	eng_surface_result *sr = NULL;
	if (rc2 == 0 && eng_surface_bar_chain_alloc(&m, ENG_FIELD_AXIAL, 10.0, &below) == 0) {
		eng_surface_signals sg = {(int)nrows, LOG_DT, data[1], data[2], ENG_QTY_DISPLACEMENT};
		/* the best of 3 (the baseline below runs 5-8x longer and averages the load out) */
		for (int q = 0; q < 3; q++) {
			eng_surface_result_free(sr);
			sr = NULL;
			t0 = eng_now();
			if (eng_surface_identify(below, ENG_FIELD_AXIAL, &sg, NULL, &sr) != 0)
				break;
			double t1 = eng_now() - t0;
			t_eng = t_eng < 0 ? t1 : fmin(t_eng, t1);
		}
	}
	size_t nfft = sr ? sr->nfft : 0, nev = sr ? sr->frf_evaluations : 0, step = sr ? sr->coef_step : 0;
	/* the baseline in this run: the same eq. 3.10-3.11 with A..D exact at every bin (the method
	 * before the interpolation), and its largest difference from the interpolated result */
	double t_dense = -1, d_dense = 0;
	if (sr && !getenv("BENCH_NO_DENSE")) {
		t0 = eng_now();
		size_t N = sr->nfft, nc = N / 2 + 1;
		double *b = calloc(N, sizeof(double));
		eng_cplx *X = malloc(sizeof(eng_cplx) * nc), *F = malloc(sizeof(eng_cplx) * nc);
		int ok = b && X && F;
		for (size_t i = 0; ok && i < nrows; i++)
			b[i] = -data[1][i];
		ok = ok && eng_fft_r2c(N, b, F) == 0;
		for (size_t i = 0; ok && i < nrows; i++)
			b[i] = data[2][i];
		ok = ok && eng_fft_r2c(N, b, X) == 0;
		for (size_t j = 0; ok && j < nc; j++) {
			eng_cplx T[4];
			ok = eng_surface_coef_exact(below, 2 * M_PI * (double)j / ((double)N * LOG_DT), T) == 0;
			eng_cplx xb = T[0] * X[j] + T[1] * F[j];
			F[j] = T[2] * X[j] + T[3] * F[j];
			X[j] = xb;
		}
		ok = ok && eng_fft_c2r(N, F, b) == 0;
		if (ok) {
			t_dense = eng_now() - t0;
			double mx = 0;
			for (size_t i = 0; i < nrows; i++) {
				d_dense = fmax(d_dense, fabs(b[i] - sr->bit_force[i]));
				mx = fmax(mx, fabs(b[i]));
			}
			d_dense /= mx;
		}
		free(b);
		free(X);
		free(F);
	}
	eng_surface_result_free(sr);
	eng_chain_free(below);
	for (int i = 0; i < 3; i++)
		free(data[i]);
	char body[4096];
	snprintf(body, sizeof body,
		 "{\"kind\":\"identify.surface\",\"model\":{\"material\":{\"youngs_modulus\":\"210 GPa\","
		 "\"density\":\"7800 kg/m3\"},\"sections\":["
		 "{\"length\":\"5 m\",\"outer_diameter\":\"12 in\",\"inner_diameter\":\"2.8 in\"},"
		 "{\"length\":\"5 m\",\"outer_diameter\":\"8 in\",\"inner_diameter\":\"2.8 in\"},"
		 "{\"length\":\"200 m\",\"outer_diameter\":\"5 in\",\"inner_diameter\":\"2.8 in\"},"
		 "{\"length\":\"200 m\",\"outer_diameter\":\"6 in\",\"inner_diameter\":\"2.8 in\"},"
		 "{\"length\":\"50 m\",\"outer_diameter\":\"8 in\",\"inner_diameter\":\"2.8 in\"},"
		 "{\"length\":\"40 m\",\"outer_diameter\":\"9 in\",\"inner_diameter\":\"2.8 in\"},"
		 "{\"length\":\"30 m\",\"outer_diameter\":\"11 in\",\"inner_diameter\":\"2.8 in\"}],"
		 "\"components\":[{\"type\":\"sensor\",\"name\":\"surface\",\"at\":\"10 m\"}],"
		 "\"damping\":{\"model\":\"viscous\",\"coefficient\":\"100 N*s/m2\"}},"
		 "\"params\":{\"upload\":\"%s\",\"sensor\":\"surface\",\"channels\":{\"time\":\"time\","
		 "\"force\":\"hookload\",\"displacement\":\"disp\"}}}",
		 id);
	api_job_spec spec;
	memset(&spec, 0, sizeof spec);
	char *res = NULL;
	int rc3 = api_job_prepare(body, strlen(body), &spec, &err);
	t0 = eng_now();
	if (rc3 == 0)
		rc3 = api_job_run(spec.canonical, dir, NULL, &res, &err);
	double t_job = eng_now() - t0;
	printf("identify.surface, a %d-sample CSV log (%.1f MB, 3 columns):\n", LOG_ROWS, mb);
	if (rc == 0)
		printf("  upload inspection (api_log_scan, every cell): %8.1f ms, %6.1f MB/s (target >= 100 "
		       "MB/s)\n",
		       1e3 * t_scan, mb / t_scan);
	else
		printf("  upload inspection failed: %s\n", err.message);
	if (rc2 == 0)
		printf("  job's column read (api_log_read_columns):     %8.1f ms, %6.1f MB/s (target >= 100 "
		       "MB/s)\n",
		       1e3 * t_read, mb / t_read);
	if (t_eng >= 0)
		printf("  engine alone (eq. 3.10-3.11, nfft %zu, A..D exact at %zu frequencies, every %zu bins,\n"
		       "    cubic between):                             %8.1f ms (target <= 300 ms)\n",
		       nfft, nev, step, 1e3 * t_eng);
	if (t_eng > 0 && t_dense > 0)
		printf("  baseline: A..D exact at every bin:             %8.1f ms; ratio %.1fx (bit force "
		       "differs by %.1e of its peak)\n",
		       1e3 * t_dense, t_dense / t_eng, d_dense);
	if (rc3 == 0)
		printf("  end to end (read, identify, result JSON of %.1f MB): %8.1f ms\n",
		       (double)strlen(res) / 1e6, 1e3 * t_job);
	else
		printf("  identification failed: %s %s\n", err.code, err.message);
	free(res);
	api_job_spec_free(&spec);
	unlink(path);
	rmdir(dir);
}

int main(void)
{
	eng_excitation sine = {.kind = ENG_EXC_SINE, .amplitude = 2e4, .frequency = 2.385};
	eng_excitation tri = {.kind = ENG_EXC_TRIANGLE, .amplitude = 2e4, .frequency = 1.7};
	if (!getenv("BENCH_NO_TIME")) {
		bench_time("Fig. 3.5 sine 20 kN 2.385 Hz", &sine);
		bench_time("Fig. 3.6 triangle 20 kN 1.7 Hz", &tri);
	}
	if (!getenv("BENCH_NO_LOG"))
		bench_log();
	return 0;
}
