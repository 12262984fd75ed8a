/* bench/bench_whirl.c: cost of the whirl simulations. (1) The FEM whirl (engine/fem3d.c:
 * Timoshenko beam, contact element, HHT-alpha) of the test BHA of tests/engine/test_fem3d.c at
 * 25, 50, 100 and 200 elements: CPU seconds per simulated second (the real-time factor) and
 * per step and dof, with the ratios to the 25-element run (banded matrices: the cost should
 * grow linearly with the elements, 2, 4, 8). (2) The lumped model of chapter 5: the RKF45
 * simulation of the thesis case (20 s) against the closed form (eq. 5.35-5.40) of the same
 * case. Both baselines are measured in the same run. CPU time is the figure to compare on a
 * shared machine (the work is single-threaded); wall time is printed alongside. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "fem3d.h"
#include "whirl_fem.h"
#include "whirl.h"

static double cpu_now(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* One FEM whirl run: backward whirl (mu 0.6, 3 Hz, wall 5e7 N/m, 3000 N side force) from
 * rest for `duration` s on nel elements. Returns 0 and fills the timings. */
static int fem_run(int nel, double duration, double *cpu, double *wall, long *steps, int *ndof, double *whz)
{
	eng_section s = {0};
	s.length = 9;
	s.outer_diameter = 0.2032;
	s.inner_diameter = 0.0714;
	eng_material mt = {210e9, 81e9, 7800, 0.3, 0.5};
	s.material = mt;
	eng_component st = {0};
	st.type = ENG_COMP_STABILIZER;
	st.at = 6;
	st.stiffness = INFINITY;
	eng_model m;
	memset(&m, 0, sizeof m);
	m.nsections = 1;
	m.sections = &s;
	m.ncomponents = 1;
	m.components = &st;
	m.top.lateral.kind = ENG_LAT_CLAMPED;
	m.bit.lateral.kind = ENG_LAT_FREE;
	eng_whirl_fem_params p = {0};
	p.model = &m;
	p.max_element_length = 9.0 / nel * (1 + 1e-9); /* nel elements: 6 m and 3 m spans divide */
	p.rotation_speed = 2 * M_PI * 3;
	p.contact_at = NAN;
	p.clearance = 1e-3;
	p.wall_stiffness = 5e7;
	p.exponent = 1;
	p.disk_radius = 0.1;
	p.side_force_amplitude = 3000;
	p.side_force_frequency = p.rotation_speed;
	p.rayleigh_stiffness = 3e-4;
	p.friction = 0.6;
	p.duration = duration;
	p.hht_alpha = 0.1;
	p.tolerance = 1e-3;
	p.output_points = 201;
	eng_whirl_fem_result r;
	double w0 = eng_now(), c0 = cpu_now();
	int st_run = eng_whirl_fem_run(&p, NULL, &r);
	*cpu = cpu_now() - c0;
	*wall = eng_now() - w0;
	if (st_run != ENG_OK) {
		fprintf(stderr, "fem whirl, %d elements: %s\n", nel, eng_strerror(st_run));
		return -1;
	}
	*steps = r.hht.naccept + r.hht.nreject;
	*ndof = 6 * r.nnodes;
	*whz = r.simulation.whirl_speed / (2 * M_PI);
	eng_whirl_fem_result_free(&r);
	return 0;
}

static eng_whirl_lumped_params lumped_case(void)
{
	eng_whirl_lumped_params p = {.mass = 1095.0,
				     .stiffness = 213124.5,
				     .damping_ratio = 0.05,
				     .contact_stiffness = 1e7,
				     .clearance = 0.005,
				     .bit_radius = 0.1,
				     .friction = 0.3,
				     .rotation_speed = 2 * M_PI * 0.4,
				     .unbalance_force = 1000.0,
				     .duration = 20.0};
	return p;
}

int main(void)
{
	/* (1) FEM whirl: 1 s of simulated time from rest (the backward whirl sets in within
	 * ~0.5 s, so most of it is whirl); ~40 s of CPU in all */
	const int nels[4] = {25, 50, 100, 200};
	const double T = 1.0;
	double base_rtf = NAN, base_step = NAN;
	printf("whirl.fem (9 m BHA, backward whirl, %.1f s simulated):\n", T);
	printf("  elements  dofs   steps   wall s   cpu s  cpu s/sim s  ratio  us/step/dof  ratio  whirl Hz\n");
	for (int k = 0; k < 4; k++) {
		double cpu, wall, whz;
		long steps;
		int ndof;
		if (fem_run(nels[k], T, &cpu, &wall, &steps, &ndof, &whz) != 0)
			continue;
		double rtf = cpu / T, per = 1e6 * cpu / ((double)steps * ndof);
		if (k == 0) {
			base_rtf = rtf;
			base_step = per;
		}
		printf("  %8d %5d %7ld %8.2f %7.2f %12.2f %6.2f %12.3f %6.2f %9.2f\n", nels[k], ndof, steps, wall, cpu,
		       rtf, rtf / base_rtf, per, per / base_step, whz);
		fflush(stdout);
	}
	printf("  (ratio of cost per simulated second to 25 elements: linear in the mesh is 2, 4, 8;\n"
	       "   per step and dof it should stay near 1)\n");

	/* (2) lumped model: simulation against the closed form of the same case */
	eng_whirl_lumped_params p = lumped_case();
	eng_whirl_lumped_result lr;
	double w0 = eng_now(), c0 = cpu_now();
	int st = eng_whirl_lumped_run(&p, NULL, &lr);
	double sim_cpu = cpu_now() - c0, sim_wall = eng_now() - w0;
	if (st != ENG_OK) {
		fprintf(stderr, "lumped simulation: %s\n", eng_strerror(st));
		return 0;
	}
	/* the closed form takes microseconds: repeat it for a measurable time */
	const long reps = 200000;
	eng_whirl_closed_form cf;
	double acc = 0;
	w0 = eng_now();
	c0 = cpu_now();
	for (long i = 0; i < reps; i++) {
		p.rotation_speed = 2 * M_PI * (0.4 + 1e-9 * (double)(i & 7)); /* not hoisted */
		eng_whirl_closed_form_solve(&p, &cf);
		acc += cf.whirl_speed;
	}
	double cf_cpu = (cpu_now() - c0) / reps, cf_wall = (eng_now() - w0) / reps;
	printf("whirl.lumped (thesis case, 20 s simulated):\n");
	printf("                          wall s       cpu s\n");
	printf("  RKF45 simulation   : %11.4g %11.4g  (%ld steps; whirl %.4f Hz, %.4f mm)\n", sim_wall, sim_cpu,
	       lr.simulation.ode.naccept + lr.simulation.ode.nreject, lr.simulation.whirl_speed / (2 * M_PI),
	       1e3 * lr.simulation.whirl_radius);
	printf("  closed form        : %11.4g %11.4g  (per solve, mean of %ld; whirl %.4f Hz)\n", cf_wall, cf_cpu,
	       reps, acc / reps / (2 * M_PI));
	printf("  simulation / closed form: %.3g (cpu)\n", sim_cpu / cf_cpu);
	eng_whirl_lumped_result_free(&lr);
	return 0;
}
