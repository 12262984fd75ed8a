/* tests/engine/test_shock.c: shock-absorber evaluation and design (sec. 3.2.7, Fig. 3.7-3.9)
 * on the subs of cases/shock-subs-section-3-2-7.json over the Table 3.1 string: the
 * expected qualitative behaviour as assertions, an exact series-spring identity, and the
 * design search against a brute-force scan written here. */
#include <stdlib.h>
#include <string.h>

#include "bar.h"
#include "check.h"
#include "response.h"

#define IN	   0.0254
#define LBF_PER_IN (4.4482216152605 / 0.0254) /* N/m */

static const double T31_RO[7] = {6.0, 4.0, 2.5, 3.0, 4.0, 4.5, 5.5};
static const double T31_L[7] = {5, 5, 200, 200, 50, 40, 30};
static eng_section secs[7];

/* Table 3.1 with the hook of Fig. 3.1; gamma = 100 N s/m2 (the thesis' Fig. 3.4 damping; the
 * case file's model is undamped, which would make the transfer functions' peaks infinite) */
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
	m.damping.model = ENG_DAMP_VISCOUS;
	m.damping.coefficient = 100;
	return m;
}

/* the three subs of the case file, directly above the bit */
static const eng_shock_candidate SUBS[3] = {
    {"sub1", 80000 * LBF_PER_IN, 800, -1},
    {"sub2", 50000 * LBF_PER_IN, 500, -1},
    {"sub3", 30000 * LBF_PER_IN, 300, -1},
};

static void test_evaluate(void)
{
	eng_model m = table31();
	enum { NF = 600 };
	static double fr[NF];
	for (int i = 0; i < NF; i++)
		fr[i] = 0.05 + (30.0 - 0.05) * i / (NF - 1);
	/* operating band: 10-600 rpm at order 3 (tricone), i.e. 0.5-30 Hz, the range of Fig. 3.8 */
	eng_shock_params p = {ENG_FIELD_AXIAL, 3, SUBS, NF, fr, 10, 600, 3, 400};
	eng_shock_result *r = NULL;
	double t0 = eng_now();
	int st = eng_shock_evaluate(&m, &p, NULL, &r);
	CHECK(st == 0 && r && r->ncases == 4, "evaluate 3 subs (st %d, %.2f s)", st, eng_now() - t0);
	if (st || !r)
		return;
	CHECK(strcmp(r->cases[0].name, "none") == 0, "case 0 is the string without a sub");
	CHECK_REL(r->band_lo_hz, 0.5, 1e-12, "band low end = 3 x 10 rpm");
	CHECK_REL(r->band_hi_hz, 30.0, 1e-12, "band high end = 3 x 600 rpm");

	/* exact identity: a sub directly above a massless bit is in series with the string, so
	 * 1/d_sub = 1/d_none + 1/(k + i w c) (eq. 3.1 in series with eq. 3.8) */
	eng_chain *c = NULL;
	eng_bar_chain_alloc(&m, ENG_FIELD_AXIAL, NULL, 0, NULL, 0, &c, NULL);
	double worst = 0;
	for (int k = 1; k <= 3; k++)
		for (int i = 0; i < NF; i++) {
			double w = 2 * M_PI * fr[i];
			eng_cplx d0;
			eng_chain_restrained(c, w, 0, &d0, NULL);
			double want =
			    cabs(1.0 / d0 + 1.0 / (SUBS[k - 1].stiffness + I * w * SUBS[k - 1].damping));
			worst = fmax(worst, fabs(r->cases[k].bit_displacement[i] - want) / want);
			worst = fmax(worst, fabs(r->cases[k].bit_force[i] * want - 1));
		}
	eng_chain_free(c);
	CHECK(worst < 1e-9, "series-spring identity 1/d_sub = 1/d + 1/(k + iwc) on the grid (worst %.1e)",
	      worst);
	/* the case without a sub reproduces |1/d| and |d| */
	double base_ok = 1;
	for (int i = 0; i < NF; i++)
		base_ok = fmin(base_ok,
			       fabs(r->cases[0].bit_displacement[i] * r->cases[0].bit_force[i] - 1) < 1e-12);
	CHECK(base_ok, "constant-force and constant-displacement curves are reciprocal (|x| |F| = 1)");

	for (int k = 1; k <= 3; k++) {
		const eng_shock_case *cs = &r->cases[k];
		const eng_shock_summary *s = &cs->summary;
		/* "the first mode hardly moves with any sub": 1 % */
		CHECK(fabs(s->first_frequency_hz / s->first_frequency_without_hz - 1) < 0.01,
		      "%s: first natural frequency %.4f Hz vs %.4f Hz without the sub (within 1 %%)",
		      cs->name, s->first_frequency_hz, s->first_frequency_without_hz);
		CHECK_REL(s->first_frequency_without_hz, 1.194, 1e-3,
			  "first natural frequency without a sub (Table 3.2)");
		int amp = 0, red = 0;
		for (int i = 0; i < NF; i++) {
			amp += cs->bit_displacement[i] > r->cases[0].bit_displacement[i];
			red += cs->bit_force[i] < r->cases[0].bit_force[i];
		}
		CHECK(amp > NF / 2, "%s: bit displacement amplified at most frequencies (%d of %d)", cs->name,
		      amp, NF);
		CHECK(red > NF / 2, "%s: bit force reduced at most frequencies (%d of %d)", cs->name, red,
		      NF);
		CHECK(s->displacement_ratio_rms > 1, "%s: band-averaged displacement amplification %.3f > 1",
		      cs->name, s->displacement_ratio_rms);
		CHECK(s->force_ratio_rms < 1, "%s: band-averaged force ratio %.3f < 1", cs->name,
		      s->force_ratio_rms);
		CHECK(s->with.peak_displacement >= s->with.rms_displacement &&
			  s->with.peak_force >= s->with.rms_force,
		      "%s: band peaks bound the band RMS", cs->name);
	}
	/* softer subs: more displacement, less force (Fig. 3.8, 3.9) */
	const eng_shock_summary *s1 = &r->cases[1].summary, *s2 = &r->cases[2].summary,
				*s3 = &r->cases[3].summary;
	CHECK(s3->displacement_ratio_rms > s2->displacement_ratio_rms &&
		  s2->displacement_ratio_rms > s1->displacement_ratio_rms,
	      "softer sub, larger displacement amplification (%.3f > %.3f > %.3f)",
	      s3->displacement_ratio_rms, s2->displacement_ratio_rms, s1->displacement_ratio_rms);
	CHECK(s3->force_ratio_rms < s2->force_ratio_rms && s2->force_ratio_rms < s1->force_ratio_rms,
	      "softer sub, larger force reduction (%.3f < %.3f < %.3f)", s3->force_ratio_rms,
	      s2->force_ratio_rms, s1->force_ratio_rms);
	eng_shock_result_free(r);
}

/* An independent evaluation of one design for the brute-force scan. */
static void scan_eval(const eng_model *m, const eng_shock_band *base, double lo, double hi, double k,
		      double c, double *phi, double *ratio)
{
	eng_shock_candidate cand = {"scan", k, c, -1};
	eng_model mm;
	eng_component *comps = NULL;
	eng_shock_band b;
	eng_shock_model_alloc(m, ENG_FIELD_AXIAL, &cand, &mm, &comps);
	eng_shock_band_eval(&mm, ENG_FIELD_AXIAL, lo, hi, 200, NULL, &b);
	free(comps);
	*phi = b.rms_force / base->rms_force;
	*ratio = b.peak_displacement / base->peak_displacement;
}

static void test_design(void)
{
	eng_model m = table31();
	/* 60-200 rpm at order 3: 3-10 Hz; stiffness 5e6-5e7 N/m (29-285 klbf/in), 500 N s/m */
	eng_shock_design_params p = {ENG_FIELD_AXIAL, 5e6, 5e7, 500, 500, -1, 60, 200, 3, 200, 1.3, 0, 1e-4};
	eng_shock_design_result r;
	double t0 = eng_now();
	int st = eng_shock_design(&m, &p, NULL, &r);
	CHECK(st == 0, "1-D design runs (st %d, %d evaluations, %.2f s)", st, r.evaluations, eng_now() - t0);
	CHECK(r.feasible, "1-D design feasible: k = %.4g N/m, force ratio %.4f, displacement ratio %.4f",
	      r.stiffness, r.summary.force_ratio_rms, r.summary.displacement_ratio_peak);
	CHECK(r.summary.displacement_ratio_peak <= 1.3 * (1 + 1e-6),
	      "1-D design meets the displacement limit 1.3");
	/* brute force: 400 log-spaced stiffnesses; the design must be at least as good as the
	 * best feasible scan point (up to the scan's own resolution, 1e-3 relative) */
	eng_shock_band base;
	eng_shock_band_eval(&m, ENG_FIELD_AXIAL, 3, 10, 200, NULL, &base);
	double best = INFINITY, kbest = 0;
	for (int i = 0; i < 400; i++) {
		double k = 5e6 * pow(10.0, i / 399.0), phi, ratio;
		scan_eval(&m, &base, 3, 10, k, 500, &phi, &ratio);
		if (ratio <= 1.3 && phi < best) {
			best = phi;
			kbest = k;
		}
	}
	CHECK(r.summary.force_ratio_rms <= best * (1 + 1e-3),
	      "1-D design optimal against a 400-point scan: %.5f (k %.4g) vs scan %.5f (k %.4g)",
	      r.summary.force_ratio_rms, r.stiffness, best, kbest);

	double best1d = r.summary.force_ratio_rms;
	/* 2-D: damping 100-1e5 N s/m as well, checked against a 60 x 12 scan and the 1-D optimum
	 * at 500 N s/m, which lies inside the damping range */
	eng_shock_design_params p2 = p;
	p2.c_min = 100;
	p2.c_max = 1e5;
	p2.grid = 12;
	p2.rtol = 1e-3;
	t0 = eng_now();
	st = eng_shock_design(&m, &p2, NULL, &r);
	CHECK(st == 0 && r.feasible,
	      "2-D design runs: k = %.4g N/m, c = %.4g N s/m, force ratio %.4f (%d evaluations, %.2f s)",
	      r.stiffness, r.damping, r.summary.force_ratio_rms, r.evaluations, eng_now() - t0);
	CHECK(r.summary.displacement_ratio_peak <= 1.3 * (1 + 1e-6),
	      "2-D design meets the displacement limit");
	CHECK(r.summary.force_ratio_rms <= best1d * (1 + 1e-3),
	      "2-D design at least as good as the 1-D one at 500 N s/m (%.5f vs %.5f)",
	      r.summary.force_ratio_rms, best1d);
	double best2 = INFINITY;
	for (int j = 0; j < 12; j++)
		for (int i = 0; i < 60; i++) {
			double k = 5e6 * pow(10.0, i / 59.0), c = 100 * pow(10.0, 3.0 * j / 11.0), phi, ratio;
			scan_eval(&m, &base, 3, 10, k, c, &phi, &ratio);
			if (ratio <= 1.3 && phi < best2)
				best2 = phi;
		}
	CHECK(r.summary.force_ratio_rms <= best2 * (1 + 1e-3),
	      "2-D design at least as good as the 720-point scan (%.5f vs %.5f)", r.summary.force_ratio_rms,
	      best2);
	/* an impossible limit is reported, not hidden */
	eng_shock_design_params p3 = p;
	p3.max_displacement_ratio = 0.5;
	st = eng_shock_design(&m, &p3, NULL, &r);
	CHECK(st == 0 && !r.feasible, "a displacement limit below 1 with a soft-only range is infeasible");
}

int main(void)
{
	test_evaluate();
	test_design();
	return check_done();
}
