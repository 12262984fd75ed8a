/* bench/bench_stickslip.c: simulated seconds per CPU second of the torsional stick-slip engine
 * (method of characteristics) for a 2500 m string, beside the first-order upwind baseline of
 * Aarsnes & Shor 2018 refined until it reaches the same accuracy. Accuracy: the largest bit
 * speed error over the run against a characteristics run at an 8x finer tolerance, on a
 * friction-free step response with viscous damping (linear: both schemes converge to it). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "stickslip.h"

#define IN 0.0254
static const eng_material steel = {210e9, 81e9, 7850, 0.3, 0.5};

static double cpu(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
	return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static eng_stickslip_result *run(const eng_model *m, eng_stickslip_params p, eng_ss_scheme sc, double tol,
				 double *sec)
{
	eng_stickslip_result *r = NULL;
	p.scheme = sc;
	p.cfl = 0.5;
	p.tolerance = tol;
	double t0 = cpu();
	int st = eng_stickslip_run_alloc(m, &p, NULL, &r);
	*sec = cpu() - t0;
	if (st)
		fprintf(stderr, "bench_stickslip: %s\n", eng_strerror(st));
	return r;
}

static double err(const eng_stickslip_result *a, const eng_stickslip_result *ref)
{
	double e = 0;
	int n = a->nsamples < ref->nsamples ? a->nsamples : ref->nsamples;
	for (int i = 0; i < n; i++)
		e = fmax(e, fabs(a->bit_speed[i] - ref->bit_speed[i]));
	return e;
}

int main(void)
{
	setvbuf(stdout, NULL, _IOLBF, 0);
	eng_section s[2] = {
	    {.length = 2300, .outer_diameter = 5 * IN, .inner_diameter = 4.276 * IN, .material = steel},
	    {.length = 200, .outer_diameter = 6.75 * IN, .inner_diameter = 2.8125 * IN, .material = steel}};
	eng_model m = {.nsections = 2, .sections = s};
	m.bit.inertia = 50;
	m.damping.model = ENG_DAMP_VISCOUS;
	m.damping.coefficient = 5;
	eng_stickslip_params p = {0};
	p.normal_force = ENG_NORMAL_SOFT_STRING;
	p.top_drive.type = ENG_SS_TD_STIFF;
	p.top_drive.speed = 1;
	p.top_drive.ramp = 0.05;
	p.bit.law = ENG_SS_BIT_OFF_BOTTOM;
	p.duration = 4;
	p.output_interval = 0.01;
	double tol = 1e-3, tm, tref, tu;
	eng_stickslip_result *ref = run(&m, p, ENG_SS_CHARACTERISTICS, tol / 8, &tref);
	eng_stickslip_result *a = run(&m, p, ENG_SS_CHARACTERISTICS, tol, &tm);
	if (!ref || !a)
		return 1;
	double ea = err(a, ref);
	printf("bench_stickslip: 2500 m string, %.0f s simulated\n", p.duration);
	printf("  characteristics: %ld cells, dt %.3g s: %.1f simulated s per CPU s, max bit speed error "
	       "%.2e rad/s\n",
	       a->cells, a->dt, p.duration / tm, ea);
	double tu_tol = tol, eprev = NAN;
	eng_stickslip_result *u = NULL;
	for (int k = 0; k < 4; k++, tu_tol /= 2) {
		eng_stickslip_result_free(u);
		u = run(&m, p, ENG_SS_UPWIND, tu_tol, &tu);
		if (!u)
			return 1;
		double eu = err(u, ref);
		printf("  upwind (CFL 0.5): %ld cells: %.2f simulated s per CPU s, error %.2e\n", u->cells,
		       p.duration / tu, eu);
		if (eu <= ea) {
			printf("  same accuracy: characteristics %.0fx faster\n", tu / tm);
			break;
		}
		if (k == 3) { /* extrapolate: error ~ cells^-q, cost ~ cells^2 */
			double q = log(eprev / eu) / log(2), need = u->cells * pow(eu / ea, 1 / q);
			printf("  upwind did not reach the characteristics' accuracy at %ld cells (%.0fx "
			       "slower); "
			       "observed order %.2f: about %.0f cells needed, about %.0fx slower than the "
			       "characteristics\n",
			       u->cells, tu / tm, q, need, tu / tm * pow(need / u->cells, 2));
		}
		eprev = eu;
	}
	eng_stickslip_result_free(u);
	eng_stickslip_result_free(a);
	eng_stickslip_result_free(ref);
	return 0;
}
