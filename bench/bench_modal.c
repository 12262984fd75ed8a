/* bench/bench_modal.c: the first 10 axial natural frequencies of the Table 3.1 string by the
 * IDSM (to 1e-6 relative) against a finite element model solved by LAPACK's banded
 * generalized eigensolver (dsbgv) on a mesh refined until its 10th mode is within 1e-4.
 * Prints both times and their ratio; both are measured in this run. */
#include <lapacke.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "bar.h"

#define IN 0.0254
static const eng_material steel = {210e9, 81e9, 7800, 0.3, 0.5};

static void table31(eng_section *s)
{
	const double ro[7] = {6.0, 4.0, 2.5, 3.0, 4.0, 4.5, 5.5}, len[7] = {5, 5, 200, 200, 50, 40, 30};
	for (int i = 0; i < 7; i++)
		s[i] = (eng_section){.length = len[i], .outer_diameter = 2 * ro[i] * IN,
				     .inner_diameter = 2.8 * IN, .material = steel};
}

/* Linear elements, consistent mass, hook mass and spring at the top node; frequencies (Hz)
 * of the first nf modes. Returns the seconds of the eigen-solve. */
static double fem(const eng_section *s, int ns, double h, int nf, double *f)
{
	int n = 1;
	for (int i = 0; i < ns; i++)
		n += (int)ceil(s[i].length / h);
	double *ab = calloc(2 * (size_t)n, sizeof(double)), *bb = calloc(2 * (size_t)n, sizeof(double));
	double *w = malloc(sizeof(double) * (size_t)n);
	/* upper band storage, kd = 1: ab[1 + i + j - j] diag at row 1, super-diagonal at row 0 */
	int node = 0;
	for (int i = 0; i < ns; i++) {
		double A = M_PI / 4 * (pow(s[i].outer_diameter, 2) - pow(s[i].inner_diameter, 2));
		int ne = (int)ceil(s[i].length / h);
		double le = s[i].length / ne, k = s[i].material.youngs_modulus * A / le;
		double m = s[i].material.density * A * le;
		for (int e = 0; e < ne; e++, node++) {
			ab[2 * node + 1] += k;
			ab[2 * (node + 1) + 1] += k;
			ab[2 * (node + 1)] += -k;
			bb[2 * node + 1] += m / 3;
			bb[2 * (node + 1) + 1] += m / 3;
			bb[2 * (node + 1)] += m / 6;
		}
	}
	ab[1] += 1e7;
	bb[1] += 23765;
	double t0 = eng_now();
	lapack_int info = LAPACKE_dsbgv(LAPACK_COL_MAJOR, 'N', 'U', n, 1, 1, ab, 2, bb, 2, w, NULL, 1);
	double t = eng_now() - t0;
	for (int i = 0; i < nf; i++)
		f[i] = info ? NAN : sqrt(fmax(w[i], 0)) / (2 * M_PI);
	free(ab);
	free(bb);
	free(w);
	return t;
}

int main(void)
{
	eng_section s[7];
	table31(s);
	eng_model m = {.nsections = 7, .sections = s};
	m.top.axial = (eng_end1){.mass = 23765, .stiffness = 1e7, .damping = 40000};
	eng_chain *ch = NULL;
	if (eng_bar_chain_alloc(&m, ENG_FIELD_AXIAL, NULL, 0, NULL, 0, &ch, NULL))
		return 1;
	double roots[10], exact[10];
	int n, below;
	/* exact reference to 1e-12 */
	eng_chain_roots(ch, 0, 10, 1e-12, NULL, exact, &n, &below);
	int reps = 0;
	double t0 = eng_now(), t_idsm;
	do {
		eng_chain_roots(ch, 0, 10, 1e-6, NULL, roots, &n, &below);
		reps++;
	} while ((t_idsm = eng_now() - t0) < 0.5);
	t_idsm /= reps;
	double worst = 0;
	for (int i = 0; i < 10; i++)
		worst = fmax(worst, fabs(roots[i] - exact[i]) / exact[i]);
	double f[10], h = 10, t_fem = 0, err = 1;
	for (; h > 1e-3; h /= 2) {
		t_fem = fem(s, 7, h, 10, f);
		err = fabs(2 * M_PI * f[9] - exact[9]) / exact[9];
		if (err < 1e-4)
			break;
	}
	/* time the converged mesh a few times for a stable figure */
	double best = t_fem;
	for (int r = 0; r < 3; r++)
		best = fmin(best, fem(s, 7, h, 10, f));
	printf("modal.axial Table 3.1, first 10 modes:\n");
	printf("  IDSM  (rtol 1e-6, worst error %.1e): %10.1f us\n", worst, 1e6 * t_idsm);
	printf("  FEM   dsbgv, h = %.4g m (10th mode error %.1e): %10.1f us\n", h, err, 1e6 * best);
	printf("  ratio FEM / IDSM: %.0fx (target >= 50x)\n", best / t_idsm);
	eng_chain_free(ch);
	return 0;
}
