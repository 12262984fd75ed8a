/* engine/whirlid.c: bit whirl identification from downhole logs (thesis ch. 7): accelerometer
 * method (sec. 7.3), contact-sensor method (sec. 7.4), windows along the log (see whirlid.h). */
#include "whirlid.h"

#include <complex.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

#include "fft.h"
#include "filter.h"
#include "interp.h"
#include "spectrum.h"
#include "stats.h"

#define TWO_PI	      (2.0 * M_PI)
#define TIME_STEP_TOL 0.05 /* a log's time step may wander by 5 % (rounded CSV times) */

/* n doubles, freed with free(). Arrays of megabytes (10^6 samples are 8 MB) are aligned to and
 * advised for transparent huge pages: their first touch then faults once per 2 MiB instead
 * of once per 4 KiB, which on a virtual machine was a tenth of the analysis. Advice the
 * kernel refuses changes nothing but the speed. */
static double *samples_alloc(size_t n)
{
	const size_t huge = (size_t)2 << 20;
	void *p = NULL;
	if (n > SIZE_MAX / sizeof(double))
		return NULL;
	if (n * sizeof(double) < 2 * huge)
		return malloc(n * sizeof(double));
	if (posix_memalign(&p, huge, n * sizeof(double)) != 0)
		return NULL;
	(void)madvise(p, (n * sizeof(double)) & ~(huge - 1), MADV_HUGEPAGE);
	return p;
}

static void why(char *reason, size_t len, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
static void why(char *reason, size_t len, const char *fmt, ...)
{
	if (!reason || !len)
		return;
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(reason, len, fmt, ap);
	va_end(ap);
}

static eng_whirlid_options opt_fill(const eng_whirlid_options *o)
{
	eng_whirlid_options r = {0};
	if (o)
		r = *o;
	if (!(r.min_whirl_radius_m > 0))
		r.min_whirl_radius_m = 1e-4;
	if (!(r.min_coherence > 0))
		r.min_coherence = 0.5;
	if (!(r.sync_tolerance > 0))
		r.sync_tolerance = 0.05;
	if (!(r.spectrum_resolution_hz > 0))
		r.spectrum_resolution_hz = 0.1;
	if (r.filter_order <= 0)
		r.filter_order = 4;
	if (r.trace_points <= 0)
		r.trace_points = 2000;
	if (r.trace_points > ENG_WHIRLID_MAX_TRACE)
		r.trace_points = ENG_WHIRLID_MAX_TRACE;
	if (r.average_bins <= 0)
		r.average_bins = 128;
	if (r.average_bins > 4096)
		r.average_bins = 4096;
	return r;
}

static int check_options(const eng_whirlid_options *o, char *reason, size_t rlen)
{
	if (!isfinite(o->window_s) || o->window_s < 0 || !isfinite(o->min_whirl_radius_m) ||
	    !isfinite(o->sync_tolerance) || o->sync_tolerance >= 1 || !(o->min_coherence <= 1) ||
	    !isfinite(o->spectrum_resolution_hz) || o->filter_order > ENG_BUTTER_MAX_ORDER) {
		why(reason, rlen,
		    "identification options out of range (window, radius threshold, "
		    "synchronous tolerance in (0, 1), coherence in (0, 1], resolution, filter "
		    "order <= %d)",
		    ENG_BUTTER_MAX_ORDER);
		return ENG_EINVAL;
	}
	return ENG_OK;
}

/* Checks a channel: present and finite. */
static int check_channel(const double *v, size_t n, const char *name, char *reason, size_t rlen)
{
	if (!v) {
		why(reason, rlen, "channel %s is missing", name);
		return ENG_EINVAL;
	}
	/* A double is not finite when its exponent bits are all ones: adding 1 to that field then
	 * carries into the sign bit. Blocks of samples are or-ed with no branch per sample,
	 * and only a block with a bad sample is searched for its index. */
	const uint64_t expo = 0x7ff0000000000000ULL, one = 1ULL << 52;
	for (size_t i0 = 0; i0 < n; i0 += 4096) {
		size_t i1 = n - i0 < 4096 ? n : i0 + 4096;
		uint64_t bad = 0;
		for (size_t i = i0; i < i1; i++) {
			uint64_t u;
			memcpy(&u, &v[i], sizeof u);
			bad |= (u & expo) + one;
		}
		if (!(bad >> 63))
			continue;
		for (size_t i = i0; i < i1; i++)
			if (!isfinite(v[i])) {
				why(reason, rlen, "channel %s has a non-finite value at sample %zu", name, i);
				return ENG_EINVAL;
			}
	}
	return ENG_OK;
}

/* The sampling rate of a uniform time base; ENG_EINVAL with a reason otherwise. */
static int time_base(const double *t, size_t n, double *fs, char *reason, size_t rlen)
{
	int rc = check_channel(t, n, "time", reason, rlen);
	if (rc)
		return rc;
	double dt = (t[n - 1] - t[0]) / (double)(n - 1);
	if (!(dt > 0)) {
		why(reason, rlen, "time does not increase along the log");
		return ENG_EINVAL;
	}
	for (size_t i = 1; i < n; i++) {
		double s = t[i] - t[i - 1];
		if (fabs(s - dt) > TIME_STEP_TOL * dt) {
			why(reason, rlen,
			    "time is not uniformly sampled: step %.6g s at sample %zu against a mean "
			    "of %.6g s",
			    s, i, dt);
			return ENG_EINVAL;
		}
	}
	*fs = 1.0 / dt;
	return ENG_OK;
}

/* Unwrapped phase of (x[i] - mx, y[i] - my), i = 0..n-1 (sec. 7.3.2 method 2, eq. 7.27).
 * bad (may be NULL): samples a shock spoiled; across a run of them the phase advances by the
 * rate of the good samples before it (an exponential mean of their steps), and only the
 * difference from that prediction is wrapped, so a gap cannot add a turn. */
static void unwrap_phase_mask(const double *x, const double *y, const unsigned char *bad, size_t n, double mx,
			      double my, double *ph)
{
	double rate = 0;
	if (bad) {
		/* the starting rate: the median step of consecutive good samples (ph as scratch) */
		size_t k = 0;
		for (size_t i = 1; i < n; i++)
			if (!bad[i] && !bad[i - 1]) {
				double d = atan2(y[i] - my, x[i] - mx) - atan2(y[i - 1] - my, x[i - 1] - mx);
				ph[k++] = d - TWO_PI * floor(d / TWO_PI + 0.5);
			}
		if (k)
			rate = eng_median(ph, k);
	}
	double prev = atan2(y[0] - my, x[0] - mx), acc = prev;
	size_t last = 0;
	ph[0] = acc;
	for (size_t i = 1; i < n; i++) {
		double a = atan2(y[i] - my, x[i] - mx);
		if (bad && bad[i]) {
			ph[i] = acc + rate * (double)(i - last);
			continue;
		}
		double pred = rate * (double)(i - last);
		double d = a - prev - pred;
		d -= TWO_PI * floor(d / TWO_PI + 0.5);
		d += pred;
		if (i - last == 1)
			rate += 0.01 * (d - rate);
		acc += d;
		ph[i] = acc;
		prev = a;
		last = i;
	}
}

static void unwrap_phase_offset(const double *x, const double *y, size_t n, double mx, double my, double *ph)
{
	unwrap_phase_mask(x, y, NULL, n, mx, my, ph);
}

/* Least-squares line of ph against t over [i0, i1) (eq. 7.11b: the linear fit of phi(t)):
 * returns the slope; *tm and *pm get the means the line passes through. */
static double ls_slope_mask(const double *t, const double *ph, const unsigned char *bad, size_t i0, size_t i1,
			    double *tm, double *pm)
{
	double mt = 0, mp = 0, m = 0;
	for (size_t i = i0; i < i1; i++)
		if (!bad || !bad[i]) {
			mt += t[i];
			mp += ph[i];
			m++;
		}
	if (m == 0) { /* every sample spoiled: the whole stretch (a number, not a reading) */
		bad = NULL;
		for (size_t i = i0; i < i1; i++) {
			mt += t[i];
			mp += ph[i];
			m++;
		}
	}
	mt /= m;
	mp /= m;
	double sxy = 0, sxx = 0;
	for (size_t i = i0; i < i1; i++)
		if (!bad || !bad[i]) {
			sxy += (t[i] - mt) * (ph[i] - mp);
			sxx += (t[i] - mt) * (t[i] - mt);
		}
	*tm = mt;
	*pm = mp;
	return sxx > 0 ? sxy / sxx : 0.0;
}

/* ---- Spectra (spectrum.h: Welch) ---------------------------------------------------- */

/* Kept under its old name for its callers (api/util.c, tests); the code is eng_welch_orbit. */
int eng_whirlid_orbit_spectrum(const double *x, const double *y, size_t n, double fs, double resolution_hz,
			       double **frequency_hz, double **psd, size_t *nout)
{
	return eng_welch_orbit(x, y, n, fs, resolution_hz, frequency_hz, psd, nout);
}

/* Frequency (in bins, fractional) of the largest value of p over bins [k0, k1] by a parabola
 * through the logarithms of the peak and its neighbours; p has np entries, periodic when wrap. */
static double peak_bin(const double *p, size_t np, long k0, long k1, int wrap)
{
	long best = k0;
	double bv = -1;
	for (long k = k0; k <= k1; k++) {
		size_t kk = (size_t)((k % (long)np + (long)np) % (long)np);
		if (p[kk] > bv) {
			bv = p[kk];
			best = k;
		}
	}
	long km = best - 1, kp = best + 1;
	if (!wrap && (km < 0 || kp >= (long)np))
		return (double)best;
	double a = log(p[(size_t)((km % (long)np + (long)np) % (long)np)] + 1e-300);
	double b = log(bv + 1e-300);
	double c = log(p[(size_t)((kp % (long)np + (long)np) % (long)np)] + 1e-300);
	double den = a - 2 * b + c;
	double d = den < 0 ? 0.5 * (a - c) / den : 0.0;
	if (d > 0.5 || d < -0.5)
		d = 0;
	return (double)best + d;
}

/* ---- Results ------------------------------------------------------------------------- */

void eng_whirlid_result_free(eng_whirlid_result *r)
{
	if (!r)
		return;
	free(r->spectrum_hz);
	free(r->spectrum_psd);
	free(r->trace_t);
	free(r->trace_phase);
	free(r->trace_x);
	free(r->trace_y);
	free(r->trace_rotation_hz);
	free(r->trace_hole_radius);
	free(r->avg_x);
	free(r->avg_y);
	free(r->pseudo_x);
	free(r->pseudo_y);
	free(r->windows);
	free(r);
}

/* What both methods share once the log is reduced to a bit-frame vector (vx, vy) with its
 * unwrapped phase: per-sample squared rotation speed w2 (rad^2/s^2; NULL when omega_given > 0),
 * per-sample hole radius rh (contact; NULL for accelerometers). */
typedef struct {
	eng_whirlid_method method;
	size_t n;
	const double *t, *vx, *vy, *ph, *w2, *rh;
	double omega_given;	  /* rad/s, or 0 */
	const eng_butter *filter; /* accelerometers: the low-pass the channels went through */
	eng_whirlid_options o;
	double *scratch;  /* n doubles */
	double *scratch2; /* n doubles (accelerometers: the phase after the offsets are out) */
	const unsigned char *bad; /* n flags: samples a shock spoiled (NULL: none) */
} wid_core;

static int good(const wid_core *c, size_t i) { return !c->bad || !c->bad[i]; }

/* Coherence of the vector (vx - mx, vy - my) over [i0, i1) against the phase line
 * pm + slope (t - tm): |eng_median(v e^{-i phi_fit})| / median |v| over the good samples (each
 * component's median), 1 for a clean whirl, near 0 for noise alone. */
static double coherence(const wid_core *c, size_t i0, size_t i1, double mx, double my, double tm, double pm,
			double slope)
{
	/* 16384 samples spread over the stretch estimate each median to about 1 %. */
	size_t step = (i1 - i0) / 16384 + 1, cnt = 0;
	double *s = c->scratch, num[2];
	for (int part = 0; part < 3; part++) {
		cnt = 0;
		for (size_t i = i0; i < i1; i += step) {
			if (!good(c, i))
				continue;
			double x = c->vx[i] - mx, y = c->vy[i] - my;
			if (part == 2) {
				s[cnt++] = sqrt(x * x + y * y);
				continue;
			}
			double a = pm + slope * (c->t[i] - tm), ca = cos(a), sa = sin(a);
			s[cnt++] = part == 0 ? x * ca + y * sa : y * ca - x * sa;
		}
		if (cnt == 0)
			return 0.0;
		if (part < 2)
			num[part] = eng_median(s, cnt);
		else {
			double den = eng_median(s, cnt);
			return den > 0 ? fmin(1.0, hypot(num[0], num[1]) / den) : 0.0;
		}
	}
	return 0.0;
}

/* Median of |(vx - mx, vy - my)| over the good samples of [i0, i1). */
static double median_magnitude(const wid_core *c, size_t i0, size_t i1, double mx, double my)
{
	size_t k = 0;
	for (size_t i = i0; i < i1; i++) {
		if (!good(c, i))
			continue;
		double dx = c->vx[i] - mx, dy = c->vy[i] - my;
		c->scratch[k++] = sqrt(dx * dx + dy * dy);
	}
	return eng_median(c->scratch, k);
}

/* Median of v over the good samples of [i0, i1). */
static double median_good(const wid_core *c, const double *v, size_t i0, size_t i1)
{
	size_t k = 0;
	for (size_t i = i0; i < i1; i++)
		if (good(c, i))
			c->scratch[k++] = v[i];
	return eng_median(c->scratch, k);
}

/* The whirl parameters over samples [i0, i1). */
static void analyse_range(const wid_core *c, size_t i0, size_t i1, eng_whirlid_window *w)
{
	size_t m = i1 - i0;
	w->t_start = c->t[i0];
	w->t_end = c->t[i1 - 1];
	/* eq. 7.9 (accelerometers): omega^2 = (a_x2 - a_x1) / 2 R1 after the low-pass; the median
	 * over the stretch keeps the rare shocks that survive the filter from biasing it. */
	double omega = c->omega_given;
	if (!(omega > 0)) {
		double w2m = median_good(c, c->w2, i0, i1);
		omega = w2m > 0 ? sqrt(w2m) : 0.0;
	}
	/* eq. 7.11b / 7.27: d(phi)/dt = Omega - omega in our sign (see whirlid.h). */
	double tm, pm, slope = ls_slope_mask(c->t, c->ph, c->bad, i0, i1, &tm, &pm);
	w->radius_includes_offsets = 0;
	double radius;
	if (c->method == ENG_WHIRLID_ACCELEROMETERS) {
		/* Two readings of the stretch. Rotating whirl: offsets out (eq. 7.18, the means over
		 * the stretch), the phase of what is left (eq. 7.11) and the radius from eq. 7.13
		 * with the median of eq. 7.14. Synchronous whirl: a constant vector in the bit frame,
		 * which the offsets of eq. 7.18 cannot be told from, so the means stay in and the
		 * phase is that of the filtered signal as it is (constant, Fig. 7.3c). The rotating
		 * reading wins when its vector turns coherently at a speed other than omega; taking
		 * the phase after the offsets are out keeps offsets larger than the whirl's own
		 * acceleration from stopping the phase. */
		/* the offsets of eq. 7.18: medians of the good samples (a shock the detector missed
		 * cannot move them) */
		double mx = median_good(c, c->vx, i0, i1), my = median_good(c, c->vy, i0, i1);
		if (!isfinite(mx) || !isfinite(my))
			mx = my = 0;
		double *phd = c->scratch2 + i0;
		double dtm, dpm;
		unwrap_phase_mask(c->vx + i0, c->vy + i0, c->bad ? c->bad + i0 : NULL, m, mx, my, phd);
		double dslope = ls_slope_mask(c->t + i0, phd, c->bad ? c->bad + i0 : NULL, 0, m, &dtm, &dpm);
		double dcoh = coherence(c, i0, i1, mx, my, dtm, dpm, dslope);
		if (dcoh >= c->o.min_coherence && fabs(dslope) > c->o.sync_tolerance * omega) {
			slope = dslope;
			w->coherence = dcoh;
			radius = median_magnitude(c, i0, i1, mx, my);
		} else if (fabs(slope) <= c->o.sync_tolerance * omega) {
			/* sec. 7.3.2 method 2, Fig. 7.3c: the phase constant over the window */
			w->coherence = coherence(c, i0, i1, 0, 0, tm, pm, slope);
			radius = median_magnitude(c, i0, i1, 0, 0);
			w->radius_includes_offsets = 1;
		} else {
			slope = dslope; /* neither reading holds: the coherence says none */
			w->coherence = dcoh;
			radius = median_magnitude(c, i0, i1, mx, my);
		}
		/* The zero-phase low-pass passed the whirl's frequency omega - Omega with the gain
		 * |H|^2 (exactly known): divide it out, so that a cutoff near the frequency
		 * difference (sec. 7.3.5 (2) asks for one above it) does not shrink the radius. */
		double g = c->filter ? eng_butter_gain(c->filter, fabs(slope) / TWO_PI) : 1.0;
		g *= g;
		double big = omega + slope; /* Omega */
		radius = big != 0 && g > 0 ? radius / (g * big * big) : INFINITY;
		w->hole_radius_m = NAN;
	} else {
		/* eq. 7.26 and 7.25 at every sample; medians over the stretch. */
		radius = median_magnitude(c, i0, i1, 0, 0);
		w->hole_radius_m = median_good(c, c->rh, i0, i1);
		w->coherence = coherence(c, i0, i1, 0, 0, tm, pm, slope);
	}
	double diff = -slope;
	w->rotation_speed_hz = omega / TWO_PI;
	w->frequency_difference_hz = diff / TWO_PI;
	w->whirl_speed_hz = (omega - diff) / TWO_PI;
	w->whirl_radius_m = radius;
	/* sec. 5.2.1 by the one rule (whirl_regime.h): an off-centre bit that does not go round
	 * (|Omega| within the synchronous tolerance of 0) is no whirl */
	eng_whirl_regime_rule rule = {c->o.min_whirl_radius_m, c->o.sync_tolerance, c->o.sync_tolerance};
	w->regime = eng_whirl_regime_classify(&rule, w->coherence >= c->o.min_coherence, omega, omega - diff, radius);
}

/* The windows along the log (sec. 7.3.5 (4)), each analysed as the whole log is: window_s
 * long (the log's duration dur / 8 by default), at most ENG_WHIRLID_MAX_WINDOWS, at least
 * ENG_WHIRLID_MIN_SAMPLES samples each. ENG_OK, ENG_ENOMEM, ENG_ECANCEL, ENG_ETIME. */
static int finish_windows(const wid_core *c, const eng_control *ctl, double dur, eng_whirlid_result *r)
{
	int rc = ENG_OK;
	size_t n = c->n;
	double ws = c->o.window_s > 0 ? c->o.window_s : dur / 8.0;
	size_t nw = (size_t)floor(dur / ws + 1e-9);
	if (nw < 1)
		nw = 1;
	if (nw > ENG_WHIRLID_MAX_WINDOWS)
		nw = ENG_WHIRLID_MAX_WINDOWS;
	size_t per = n / nw;
	if (per < ENG_WHIRLID_MIN_SAMPLES) {
		nw = n / ENG_WHIRLID_MIN_SAMPLES;
		per = n / nw;
	}
	r->windows = calloc(nw, sizeof *r->windows);
	if (!r->windows)
		return ENG_ENOMEM;
	r->nwindows = (int)nw;
	for (size_t k = 0; k < nw && rc == ENG_OK; k++) {
		if ((rc = eng_control_check(ctl)) == ENG_OK)
			analyse_range(c, k * per, k + 1 == nw ? n : (k + 1) * per, &r->windows[k]);
	}
	return rc;
}

/* The time series of r decimated to at most trace_points. *mx, *my get the means taken out of
 * the two components: for accelerometers outside a synchronous whirl the offsets of eq. 7.18
 * (and the phase is then the one after they are out, as the rotating reading used); 0
 * otherwise. Needs r->whole. ENG_OK or ENG_ENOMEM. */
static int finish_traces(const wid_core *c, eng_whirlid_result *r, double *mx, double *my)
{
	size_t n = c->n;
	size_t stride = (n + (size_t)c->o.trace_points - 1) / (size_t)c->o.trace_points;
	size_t nt = (n + stride - 1) / stride;
	r->trace_t = malloc(nt * sizeof(double));
	r->trace_phase = malloc(nt * sizeof(double));
	r->trace_x = malloc(nt * sizeof(double));
	r->trace_y = malloc(nt * sizeof(double));
	r->trace_rotation_hz = malloc(nt * sizeof(double));
	r->trace_hole_radius = malloc(nt * sizeof(double));
	if (!r->trace_t || !r->trace_phase || !r->trace_x || !r->trace_y || !r->trace_rotation_hz ||
	    !r->trace_hole_radius)
		return ENG_ENOMEM;
	r->ntrace = nt;
	int offsets = c->method == ENG_WHIRLID_ACCELEROMETERS && r->whole.regime != ENG_WHIRL_FORWARD_SYNCHRONOUS;
	*mx = *my = 0;
	if (offsets) {
		for (size_t i = 0; i < n; i++) {
			*mx += c->vx[i];
			*my += c->vy[i];
		}
		*mx /= (double)n;
		*my /= (double)n;
	}
	const double *tph = c->ph;
	if (offsets && c->scratch2) {
		unwrap_phase_offset(c->vx, c->vy, n, *mx, *my, c->scratch2);
		tph = c->scratch2;
	}
	for (size_t j = 0; j < nt; j++) {
		size_t i = j * stride;
		r->trace_t[j] = c->t[i];
		r->trace_phase[j] = tph[i];
		r->trace_x[j] = c->vx[i] - *mx;
		r->trace_y[j] = c->vy[i] - *my;
		r->trace_rotation_hz[j] = c->w2 ? sqrt(fmax(c->w2[i], 0.0)) / TWO_PI : NAN;
		r->trace_hole_radius[j] = c->rh ? c->rh[i] : NAN;
	}
	return ENG_OK;
}

/* eq. 7.19-7.20: time-domain average of the two components (means mx, my out) over the
 * period of the bit-frame signal, 2 pi / |omega - Omega|, which r->whole has just given, over
 * the whole periods of the log (duration dur). Samples are binned by their phase within the
 * period, so the sampling need not be a multiple of it. No average (nperiod_bins stays 0) when
 * synchronous, no whirl, a log shorter than a period or fewer samples per period than bins.
 * ENG_OK or ENG_ENOMEM. */
static int period_average(const wid_core *c, double dur, double mx, double my, eng_whirlid_result *r)
{
	double diff = TWO_PI * r->whole.frequency_difference_hz;
	if (r->whole.regime == ENG_WHIRL_FORWARD_SYNCHRONOUS || r->whole.regime == ENG_WHIRL_NONE ||
	    !(fabs(diff) > 0))
		return ENG_OK;
	double T = TWO_PI / fabs(diff);
	int periods = (int)floor(dur / T);
	if (periods < 1)
		return ENG_OK;
	int M = c->o.average_bins;
	r->avg_x = calloc((size_t)M, sizeof(double));
	r->avg_y = calloc((size_t)M, sizeof(double));
	double *cnt = calloc((size_t)M, sizeof(double));
	if (!r->avg_x || !r->avg_y || !cnt) {
		free(cnt);
		return ENG_ENOMEM;
	}
	for (size_t i = 0; i < c->n; i++) {
		double u = (c->t[i] - c->t[0]) / T;
		if (u >= periods)
			break;
		int b = (int)((u - floor(u)) * M);
		if (b >= M)
			b = M - 1;
		r->avg_x[b] += c->vx[i] - mx;
		r->avg_y[b] += c->vy[i] - my;
		cnt[b] += 1;
	}
	int empty = 0;
	for (int b = 0; b < M; b++) {
		if (cnt[b] > 0) {
			r->avg_x[b] /= cnt[b];
			r->avg_y[b] /= cnt[b];
		} else {
			empty = 1;
		}
	}
	free(cnt);
	if (empty) { /* fewer samples per period than bins: no average */
		free(r->avg_x);
		free(r->avg_y);
		r->avg_x = r->avg_y = NULL;
		return ENG_OK;
	}
	r->nperiod_bins = M;
	r->periods_averaged = periods;
	r->period_s = T;
	return ENG_OK;
}

/* Accelerometers, on the average of period_average: the averaged period with the low-pass gain
 * divided out harmonic by harmonic (|H|^2 of the zero-phase filter at k / T, exactly known), so
 * that it and the trajectory keep the whirl's amplitude; harmonics the filter cut below 50 %
 * are dropped, not amplified (past the cutoff there is more noise than whirl). Then eq. 7.15:
 * the pseudo-trajectory, the period integrated twice. For a periodic signal with no mean the
 * double integral with zero mean is X_k = -A_k / (k 2 pi / T)^2. ENG_OK, ENG_ENOMEM, the
 * FFT's errors. */
static int pseudo_trajectory(const wid_core *c, eng_whirlid_result *r)
{
	int rc = ENG_OK, M = r->nperiod_bins;
	double T = r->period_s;
	r->pseudo_x = malloc((size_t)M * sizeof(double));
	r->pseudo_y = malloc((size_t)M * sizeof(double));
	eng_cplx *spec = malloc(((size_t)M / 2 + 1) * sizeof(eng_cplx));
	eng_cplx *ispec = malloc(((size_t)M / 2 + 1) * sizeof(eng_cplx));
	if (!r->pseudo_x || !r->pseudo_y || !spec || !ispec) {
		rc = ENG_ENOMEM;
		goto out;
	}
	for (int comp = 0; comp < 2 && rc == ENG_OK; comp++) {
		double *a = comp ? r->avg_y : r->avg_x;
		double *xo = comp ? r->pseudo_y : r->pseudo_x;
		if ((rc = eng_fft_r2c((size_t)M, a, spec)))
			break;
		spec[0] = 0;
		ispec[0] = 0;
		for (int k = 1; k <= M / 2; k++) {
			double wk = TWO_PI * k / T, g = 1.0;
			if (c->filter) {
				g = eng_butter_gain(c->filter, k / T);
				g *= g;
			}
			if (2 * k == M || g < 0.5) {
				spec[k] = ispec[k] = 0;
				continue;
			}
			spec[k] /= g;
			ispec[k] = -spec[k] / (wk * wk);
		}
		if ((rc = eng_fft_c2r((size_t)M, spec, a)))
			break;
		rc = eng_fft_c2r((size_t)M, ispec, xo);
	}
out:
	free(spec);
	free(ispec);
	return rc;
}

/* Windows along the log, the whole-log values, the traces and the time-domain average. */
static int finish(const wid_core *c, const eng_control *ctl, eng_whirlid_result *r)
{
	int rc;
	size_t n = c->n;
	double mx, my;
	analyse_range(c, 0, n, &r->whole);
	/* The log spans n steps of dt (the last sample stands for its own step). */
	double dur = (c->t[n - 1] - c->t[0]) * (double)n / (double)(n - 1);
	if ((rc = finish_windows(c, ctl, dur, r)))
		goto out;
	eng_control_progress(ctl, 0.9);
	if ((rc = finish_traces(c, r, &mx, &my)) || (rc = period_average(c, dur, mx, my, r)))
		goto out;
	if (r->nperiod_bins && c->method == ENG_WHIRLID_ACCELEROMETERS)
		rc = pseudo_trajectory(c, r);
out:
	return rc;
}

static eng_whirlid_result *result_alloc(eng_whirlid_method m)
{
	eng_whirlid_result *r = calloc(1, sizeof *r);
	if (r) {
		r->method = m;
		r->spectrum_peak_hz = r->spectrum_frequency_difference_hz = NAN;
		r->spectrum_whirl_speed_hz = NAN;
	}
	return r;
}

/* ---- Accelerometers (sec. 7.3) ------------------------------------------------------- */

typedef struct {
	double fs;
	eng_butter filter;
	double *w2;  /* omega^2 of eq. 7.9 at every sample (first the filtered a_x1) */
	double *axb; /* eq. 7.10a (first the filtered a_x2) */
	double *fy;  /* filtered a_y: a_yb of eq. 7.10b */
	unsigned char *bad; /* samples a shock spoiled (NULL: none excluded) */
	size_t shocks, excluded;
} accel_filtered;

static void accel_filtered_free(accel_filtered *a)
{
	free(a->w2);
	free(a->axb);
	free(a->fy);
	free(a->bad);
	memset(a, 0, sizeof *a);
}

#define SHOCK_Z 5.0 /* robust standard deviations of the residual that make a shock: a
			   vibration above the band (MAD 0.7 of its amplitude) stays 5x below */
#define SHOCK_GUARD_PERIODS 1.5	 /* cutoff periods excluded either side (the filtfilt spread) */
#define SHOCK_MAX_EXCLUDED 0.5	 /* more than this fraction flagged: not shocks, the log's own
				    statistics (nothing excluded) */

/* Flags in bad[] the samples where the raw channel departs from its low-passed version by
 * more than SHOCK_Z robust standard deviations (1.4826 MAD of the residual: white noise and
 * vibrations above the band set it, shocks of a few samples do not); *runs counts the
 * flagged runs (those closer than a cutoff period are one shock). work: n doubles. */
static void shock_flags(const double *raw, const double *filt, size_t n, size_t gap, double *work,
			unsigned char *bad, size_t *runs)
{
	for (size_t i = 0; i < n; i++)
		work[i] = raw[i] - filt[i];
	double med = eng_median(work, n);
	for (size_t i = 0; i < n; i++)
		work[i] = fabs(raw[i] - filt[i] - med);
	double mad = eng_median(work, n);
	double thr = SHOCK_Z * 1.4826 * mad;
	size_t last = (size_t)-1;
	for (size_t i = 0; i < n; i++) {
		double r = fabs(raw[i] - filt[i] - med);
		if (!(r > thr) || !(thr > 0))
			continue;
		if (last == (size_t)-1 || i - last > gap)
			(*runs)++;
		bad[i] = 1;
		last = i;
	}
}

/* The shock mask of the three channels (filtered versions in f1, f2, fy): flags widened by
 * the filter's spread into a->bad; nothing excluded when most of the log is flagged. */
static int shock_mask(const eng_whirlid_accel *in, accel_filtered *a, const double *f1, const double *f2,
		      const double *fy, double *work)
{
	size_t n = in->n, runs = 0;
	size_t gap = (size_t)ceil(a->fs / in->lowpass_hz);
	size_t guard = (size_t)ceil(SHOCK_GUARD_PERIODS * a->fs / in->lowpass_hz);
	unsigned char *raw = calloc(n, 1);
	a->bad = calloc(n, 1);
	if (!raw || !a->bad) {
		free(raw);
		return ENG_ENOMEM;
	}
	size_t r1 = 0, r2 = 0, r3 = 0;
	shock_flags(in->ax1, f1, n, gap, work, raw, &r1);
	shock_flags(in->ax2, f2, n, gap, work, raw, &r2);
	shock_flags(in->ay, fy, n, gap, work, raw, &r3);
	size_t last = (size_t)-1, excl = 0;
	for (size_t i = 0; i < n; i++) {
		if (!raw[i])
			continue;
		if (last == (size_t)-1 || i - last > gap)
			runs++;
		last = i;
		size_t lo = i > guard ? i - guard : 0, hi = i + guard < n ? i + guard : n - 1;
		for (size_t k = lo; k <= hi; k++)
			a->bad[k] = 1;
	}
	for (size_t i = 0; i < n; i++)
		excl += a->bad[i];
	free(raw);
	a->shocks = runs;
	a->excluded = excl;
	if ((double)excl > SHOCK_MAX_EXCLUDED * (double)n) {
		free(a->bad);
		a->bad = NULL;
		a->excluded = 0;
	}
	return ENG_OK;
}

/* Validates the channels, low-passes them (sec. 7.3.5 (1), (2)) and forms eq. 7.9 and 7.10a. */
static int accel_prepare(const eng_whirlid_accel *in, const eng_whirlid_options *o, const eng_control *ctl,
			 accel_filtered *a, char *reason, size_t rlen)
{
	int rc = ENG_OK;
	double *work = NULL;
	memset(a, 0, sizeof *a);
	if (!in) {
		why(reason, rlen, "accelerometer channels are missing");
		return ENG_EINVAL;
	}
	size_t n = in->n;
	if (n < ENG_WHIRLID_MIN_SAMPLES) {
		why(reason, rlen, "the log has %zu samples; at least %d are needed", n,
		    ENG_WHIRLID_MIN_SAMPLES);
		return ENG_EINVAL;
	}
	if ((rc = time_base(in->time, n, &a->fs, reason, rlen)) ||
	    (rc = check_channel(in->ax1, n, "ax1", reason, rlen)) ||
	    (rc = check_channel(in->ax2, n, "ax2", reason, rlen)) ||
	    (rc = check_channel(in->ay, n, "ay", reason, rlen)))
		return rc;
	if (!(in->accelerometer_radius > 0) || !isfinite(in->accelerometer_radius)) {
		why(reason, rlen, "accelerometer_radius must be positive");
		return ENG_EINVAL;
	}
	eng_butter f;
	if (!isfinite(in->lowpass_hz) || !(in->lowpass_hz > 0) || in->lowpass_hz >= 0.5 * a->fs ||
	    eng_butter_design(o->filter_order, in->lowpass_hz, a->fs, &f)) {
		why(reason, rlen, "lowpass %.6g Hz must lie between 0 and the Nyquist frequency %.6g Hz",
		    in->lowpass_hz, 0.5 * a->fs);
		return ENG_EINVAL;
	}
	a->filter = f;
	size_t pad = eng_butter_padding(&f);
	if (n <= 2 * pad) {
		why(reason, rlen,
		    "the log (%.6g s) is too short for a %.6g Hz low-pass: it needs more than "
		    "%.6g s (6 periods of the cutoff)",
		    (double)(n - 1) / a->fs, in->lowpass_hz, (double)(2 * pad) / a->fs);
		return ENG_EINVAL;
	}
	a->w2 = samples_alloc(n);
	a->axb = samples_alloc(n);
	a->fy = samples_alloc(n);
	work = samples_alloc(n + 2 * pad);
	if (!a->w2 || !a->axb || !a->fy || !work) {
		rc = ENG_ENOMEM;
		goto out;
	}
	if ((rc = eng_butter_filtfilt(&f, n, in->ax1, a->w2, work)) || (rc = eng_control_check(ctl)) ||
	    (rc = eng_butter_filtfilt(&f, n, in->ax2, a->axb, work)) || (rc = eng_control_check(ctl)) ||
	    (rc = eng_butter_filtfilt(&f, n, in->ay, a->fy, work)))
		goto out;
	if ((rc = shock_mask(in, a, a->w2, a->axb, a->fy, work)))
		goto out;
	double R1 = in->accelerometer_radius, sum = 0;
	for (size_t i = 0; i < n; i++) {
		double f1 = a->w2[i], f2 = a->axb[i];
		a->w2[i] = (f2 - f1) / (2.0 * R1); /* eq. 7.9 squared */
		a->axb[i] = 0.5 * (f1 + f2);	   /* eq. 7.10a */
		sum += a->w2[i];
	}
	if (!(sum > 0)) {
		why(reason, rlen,
		    "ax2 - ax1 is not positive on average: the bit is not rotating or "
		    "ax1 and ax2 are swapped (eq. 7.8)");
		rc = ENG_EINVAL;
		goto out;
	}
out:
	free(work);
	if (rc)
		accel_filtered_free(a);
	return rc;
}

int eng_whirlid_accelerometers(const eng_whirlid_accel *in, const eng_whirlid_options *opt,
			       const eng_control *ctl, eng_whirlid_result **out, char *reason,
			       size_t reason_len)
{
	int rc = ENG_OK;
	accel_filtered a = {0};
	eng_whirlid_result *r = NULL;
	double *ph = NULL, *scratch = NULL, *scratch2 = NULL, *psd2 = NULL;
	eng_whirlid_options o = opt_fill(opt);
	why(reason, reason_len, "%s", "");
	if (!out) {
		why(reason, reason_len, "no result pointer");
		return ENG_EINVAL;
	}
	*out = NULL;
	if ((rc = check_options(&o, reason, reason_len)) ||
	    (rc = accel_prepare(in, &o, ctl, &a, reason, reason_len)))
		goto out;
	size_t n = in->n;
	r = result_alloc(ENG_WHIRLID_ACCELEROMETERS);
	ph = samples_alloc(n);
	scratch = samples_alloc(n);
	scratch2 = samples_alloc(n);
	if (!r || !ph || !scratch || !scratch2) {
		rc = ENG_ENOMEM;
		goto out;
	}
	r->sample_hz = a.fs;
	/* eq. 7.11a: the phase of the filtered bit-centre acceleration (a_xb, a_yb). */
	unwrap_phase_mask(a.axb, a.fy, a.bad, n, 0, 0, ph);
	eng_control_progress(ctl, 0.4);
	wid_core c = {.method = ENG_WHIRLID_ACCELEROMETERS,
		      .n = n,
		      .t = in->time,
		      .vx = a.axb,
		      .vy = a.fy,
		      .ph = ph,
		      .w2 = a.w2,
		      .rh = NULL,
		      .omega_given = 0,
		      .o = o,
		      .filter = &a.filter,
		      .scratch = scratch,
		      .scratch2 = scratch2,
		      .bad = a.bad};
	r->shocks_detected = a.shocks;
	r->samples_excluded = a.excluded;
	if ((rc = finish(&c, ctl, r)))
		goto out;

	/* Method 1 of sec. 7.3.2: the autospectrum. The complex a_xb + i a_yb keeps the sign of
	 * its frequency Omega - omega; the one-sided autospectrum of a_xb is what Fig. 7.6 shows. */
	size_t L = eng_welch_length(n, a.fs, o.spectrum_resolution_hz);
	r->nspectrum = L / 2 + 1;
	r->spectrum_hz = malloc(r->nspectrum * sizeof(double));
	r->spectrum_psd = calloc(r->nspectrum, sizeof(double));
	psd2 = calloc(L, sizeof(double));
	if (!r->spectrum_hz || !r->spectrum_psd || !psd2) {
		rc = ENG_ENOMEM;
		goto out;
	}
	for (size_t k = 0; k < r->nspectrum; k++)
		r->spectrum_hz[k] = (double)k * a.fs / (double)L;
	if ((rc = eng_welch_complex(a.axb, a.fy, n, L, a.fs, r->spectrum_psd, psd2)))
		goto out;
	/* Search |f| in [3 bins, lowpass]: the Hann main lobe of the mean spans 2 bins. */
	long kmax = (long)floor(in->lowpass_hz * (double)L / a.fs);
	if (kmax > (long)L / 2 - 1)
		kmax = (long)L / 2 - 1;
	if ((r->whole.regime == ENG_WHIRL_FORWARD || r->whole.regime == ENG_WHIRL_BACKWARD) && kmax >= 3) {
		double bp = peak_bin(psd2, L, 3, kmax, 1), bn = peak_bin(psd2, L, -kmax, -3, 1);
		size_t ip = (size_t)lround(bp) % L, in_ = (size_t)(lround(bn) + (long)L) % L;
		double kb = psd2[ip] >= psd2[in_] ? bp : bn;
		r->spectrum_peak_hz = kb * a.fs / (double)L;
		r->spectrum_frequency_difference_hz = -r->spectrum_peak_hz;
		r->spectrum_whirl_speed_hz = r->whole.rotation_speed_hz + r->spectrum_peak_hz;
	}
	eng_control_progress(ctl, 1.0);
	*out = r;
	r = NULL;
out:
	accel_filtered_free(&a);
	free(ph);
	free(scratch);
	free(scratch2);
	free(psd2);
	eng_whirlid_result_free(r);
	return rc;
}

/* ---- Contact sensors (sec. 7.4) ------------------------------------------------------ */

static int contact_check(const eng_whirlid_contact *in, char *reason, size_t rlen)
{
	char name[32];
	if (in->nsensors < 3) {
		why(reason, rlen,
		    "%d contact sensors: at least 3 are needed to fix the hole circle "
		    "(eq. 7.24)",
		    in->nsensors);
		return ENG_EINVAL;
	}
	if (in->nsensors > ENG_WHIRLID_MAX_SENSORS) {
		why(reason, rlen, "%d contact sensors: at most %d are supported", in->nsensors,
		    ENG_WHIRLID_MAX_SENSORS);
		return ENG_EINVAL;
	}
	if (!in->sensor || !in->angle) {
		why(reason, rlen, "contact sensor channels are missing");
		return ENG_EINVAL;
	}
	if (in->n < ENG_WHIRLID_MIN_SAMPLES) {
		why(reason, rlen, "the log has %zu samples; at least %d are needed", in->n,
		    ENG_WHIRLID_MIN_SAMPLES);
		return ENG_EINVAL;
	}
	for (int i = 0; i < in->nsensors; i++) {
		snprintf(name, sizeof name, "sensors[%d]", i);
		int rc = check_channel(in->sensor[i], in->n, name, reason, rlen);
		if (rc)
			return rc;
		if (!isfinite(in->angle[i])) {
			why(reason, rlen, "the angle of sensors[%d] is not finite", i);
			return ENG_EINVAL;
		}
	}
	/* Distinct angles modulo 2 pi: two sensors at one angle add no geometry. */
	for (int i = 0; i < in->nsensors; i++)
		for (int j = i + 1; j < in->nsensors; j++) {
			double d = remainder(in->angle[i] - in->angle[j], TWO_PI);
			if (fabs(d) < 1e-6) {
				why(reason, rlen,
				    "sensors[%d] and sensors[%d] are at the same angle "
				    "(%.6g deg)",
				    i, j, in->angle[i] * 180 / M_PI);
				return ENG_EINVAL;
			}
		}
	if (!(in->bit_radius > 0) || !isfinite(in->bit_radius)) {
		why(reason, rlen, "bit_radius must be positive");
		return ENG_EINVAL;
	}
	if (in->ncalibration) {
		int m = in->ncalibration;
		if (m < 2 || m > ENG_WHIRLID_MAX_CALIBRATION || !in->cal_output || !in->cal_distance) {
			why(reason, rlen, "the calibration needs between 2 and %d points",
			    ENG_WHIRLID_MAX_CALIBRATION);
			return ENG_EINVAL;
		}
		for (int i = 0; i < m; i++)
			if (!isfinite(in->cal_output[i]) || !isfinite(in->cal_distance[i])) {
				why(reason, rlen, "calibration point %d is not finite", i);
				return ENG_EINVAL;
			}
		double so = in->cal_output[1] - in->cal_output[0];
		double sd = in->cal_distance[1] - in->cal_distance[0];
		for (int i = 1; i < m; i++) {
			double a = in->cal_output[i] - in->cal_output[i - 1];
			double b = in->cal_distance[i] - in->cal_distance[i - 1];
			if (!(a * so > 0) || !(b * sd > 0)) {
				why(reason, rlen,
				    "the calibration is not strictly monotonic at point %d (output %.6g, "
				    "distance %.6g): a sensor output must map to one distance",
				    i, in->cal_output[i], in->cal_distance[i]);
				return ENG_EINVAL;
			}
		}
	}
	if (!(in->rotation_speed_hz >= 0) || !isfinite(in->rotation_speed_hz)) {
		why(reason, rlen, "rotation_speed must be positive");
		return ENG_EINVAL;
	}
	if (in->rotation_speed_hz == 0 && !in->accel) {
		why(reason, rlen,
		    "the rotation speed is neither given nor measured: give "
		    "rotation_speed or accelerometer channels");
		return ENG_EINVAL;
	}
	if (in->rotation_speed_hz == 0 && in->accel->n != in->n) {
		why(reason, rlen, "the accelerometer channels do not have the sensors' length");
		return ENG_EINVAL;
	}
	return ENG_OK;
}

/* eq. 7.28-7.29: the least-squares solution of A X = b for X = (X_o, Y_o, q). The column of
 * -1 in A is orthogonal to the centred point coordinates, so with the points taken about
 * their centroid the normal equations split into q = mean |p|^2 and a 2x2 system for the
 * centre; this is the same least-squares solution, computed without cancellation.
 * Returns 0, or -1 when the points do not fix a circle. */
static int circle_fit(int m, const double *px, const double *py, double *xo, double *yo, double *rh)
{
	double cx = 0, cy = 0;
	for (int i = 0; i < m; i++) {
		cx += px[i];
		cy += py[i];
	}
	cx /= m;
	cy /= m;
	double sxx = 0, syy = 0, sxy = 0, sxz = 0, syz = 0, zz = 0;
	for (int i = 0; i < m; i++) {
		double x = px[i] - cx, y = py[i] - cy, z = x * x + y * y;
		sxx += x * x;
		syy += y * y;
		sxy += x * y;
		sxz += x * z;
		syz += y * z;
		zz += z;
	}
	double det = sxx * syy - sxy * sxy;
	if (!(det > 1e-12 * (sxx + syy) * (sxx + syy)))
		return -1;
	double a = 0.5 * (sxz * syy - syz * sxy) / det;
	double b = 0.5 * (syz * sxx - sxz * sxy) / det;
	*xo = cx + a;
	*yo = cy + b;
	*rh = sqrt(a * a + b * b + zz / m); /* eq. 7.25: R_h^2 = X_o^2 + Y_o^2 - q */
	return 0;
}

/* The calibration of in as a PCHIP interpolant from raw output to distance, its points sorted
 * by increasing output (a sensor whose output falls as the gap grows has a decreasing table). */
typedef struct {
	eng_pchip_table tab;
	double *x; /* the sorted outputs, which tab borrows */
} contact_cal;

static void contact_cal_free(contact_cal *c)
{
	eng_pchip_table_free(&c->tab);
	free(c->x);
	memset(c, 0, sizeof *c);
}

/* Builds *c (zeroed by the caller) from in's table (ncalibration > 0); freed with
 * contact_cal_free, also on error. ENG_OK or ENG_ENOMEM. */
static int contact_cal_init(const eng_whirlid_contact *in, contact_cal *c)
{
	int rc = ENG_ENOMEM, m = in->ncalibration;
	double *caly = malloc((size_t)m * sizeof(double));
	double *cald = malloc((size_t)m * sizeof(double));
	if (!(c->x = malloc((size_t)m * sizeof(double))) || !caly || !cald)
		goto out;
	int rev = in->cal_output[1] < in->cal_output[0];
	for (int i = 0; i < m; i++) {
		c->x[i] = in->cal_output[rev ? m - 1 - i : i];
		caly[i] = in->cal_distance[rev ? m - 1 - i : i];
	}
	eng_pchip_slopes(m, c->x, caly, cald);
	rc = eng_pchip_table_init(&c->tab, m, c->x, caly, cald);
out:
	free(caly);
	free(cald);
	return rc;
}

/* The one pass of the contact-sensor method over the log: at every sample the distances (eq.
 * 7.23, from the calibration when there is one) and the hole circle they fix (eq. 7.28-7.29);
 * and, on the way, the sensors' distance autospectra by Welch's method for the hitting
 * frequency (eq. 7.21-7.22). The distances are computed once and never stored whole (8 sensors
 * x 10^6 samples would be 64 MB touched once, slower than evaluating the interpolant): the last
 * L of each sensor are kept in a ring, and each Welch segment is transformed as soon as it is
 * complete. */
typedef struct {
	const eng_whirlid_contact *in;
	const eng_pchip_table *tab; /* NULL: the sensor columns are distances */
	double ca[ENG_WHIRLID_MAX_SENSORS], sa[ENG_WHIRLID_MAX_SENSORS]; /* the sensor angles */
	int at[ENG_WHIRLID_MAX_SENSORS]; /* each sensor's table interval at its previous sample */
	size_t L, hop, nseg;		 /* Welch segments */
	double *ring;			 /* nsensors x L: the last L distances of each sensor */
	double *lin;			 /* L: one sensor's segment in time order */
	eng_welch *welch;
} contact_pass;

static void contact_pass_free(contact_pass *p)
{
	free(p->ring);
	free(p->lin);
	eng_welch_free(p->welch);
	memset(p, 0, sizeof *p);
}

/* Sets up *p for the log of in at fs Hz (tab: its calibration, or NULL) and r's spectrum arrays
 * (frequencies filled, PSD zero). ENG_OK or ENG_ENOMEM (then the caller frees p and r). */
static int contact_pass_init(contact_pass *p, const eng_whirlid_contact *in, const eng_pchip_table *tab,
			     double fs, const eng_whirlid_options *o, eng_whirlid_result *r)
{
	size_t n = in->n, ns = (size_t)in->nsensors;
	memset(p, 0, sizeof *p);
	p->in = in;
	p->tab = tab;
	for (size_t s = 0; s < ns; s++) {
		p->ca[s] = cos(in->angle[s]);
		p->sa[s] = sin(in->angle[s]);
		p->at[s] = -1;
	}
	p->L = eng_welch_length(n, fs, o->spectrum_resolution_hz);
	p->hop = p->L / 2;
	p->nseg = eng_welch_segments(n, p->L);
	r->nspectrum = p->L / 2 + 1;
	r->spectrum_hz = malloc(r->nspectrum * sizeof(double));
	r->spectrum_psd = calloc(r->nspectrum, sizeof(double));
	p->ring = malloc(ns * p->L * sizeof(double));
	p->lin = malloc(p->L * sizeof(double));
	if (!r->spectrum_hz || !r->spectrum_psd || !p->ring || !p->lin)
		return ENG_ENOMEM;
	for (size_t k = 0; k < r->nspectrum; k++)
		r->spectrum_hz[k] = (double)k * fs / (double)p->L;
	return eng_welch_alloc(p->L, fs, p->nseg, 0, &p->welch);
}

/* Sample i: each sensor's distance into the ring at pos, and the circle they fix into xo, yo,
 * rh[i]. A sample that fixes no circle repeats the previous one (the centred bit at the first)
 * and returns 1; 0 otherwise. */
static int contact_sample(contact_pass *p, size_t i, size_t pos, double *xo, double *yo, double *rh,
			  size_t *clamped)
{
	const eng_whirlid_contact *in = p->in;
	double px[ENG_WHIRLID_MAX_SENSORS], py[ENG_WHIRLID_MAX_SENSORS];
	for (int s = 0; s < in->nsensors; s++) {
		double d = in->sensor[s][i];
		if (p->tab)
			d = eng_pchip_table_eval(p->tab, d, clamped, &p->at[s]);
		p->ring[(size_t)s * p->L + pos] = d;
		double rr = in->bit_radius + d;
		px[s] = rr * p->ca[s];
		py[s] = rr * p->sa[s];
	}
	if (!circle_fit(in->nsensors, px, py, &xo[i], &yo[i], &rh[i]))
		return 0;
	xo[i] = i ? xo[i - 1] : 0.0;
	yo[i] = i ? yo[i - 1] : 0.0;
	rh[i] = i ? rh[i - 1] : in->bit_radius;
	return 1;
}

/* A complete segment in the ring, its oldest sample at pos: each sensor's periodogram added to
 * psd. ENG_OK or the FFT's error. */
static int contact_segment(contact_pass *p, size_t pos, double *psd)
{
	int rc = ENG_OK;
	size_t L = p->L;
	for (int s = 0; s < p->in->nsensors && rc == ENG_OK; s++) {
		const double *rs = p->ring + (size_t)s * L;
		memcpy(p->lin, rs + pos, (L - pos) * sizeof(double));
		memcpy(p->lin + (L - pos), rs, pos * sizeof(double));
		rc = eng_welch_add_real(p->welch, p->lin, psd);
	}
	return rc;
}

/* The pass over all n samples: hole centre (xo, yo) and radius rh at each, r's spectrum the
 * mean of the sensors' autospectra. ENG_EINVAL (with a reason) when more than a tenth of the
 * samples fix no circle; ENG_ECANCEL, ENG_ETIME; the FFT's errors. */
static int contact_circles(contact_pass *p, const eng_control *ctl, eng_whirlid_result *r, double *xo,
			   double *yo, double *rh, char *reason, size_t rlen)
{
	size_t n = p->in->n, failed = 0, pos = 0, done = 0;
	int rc = ENG_OK;
	for (size_t i = 0; i < n && rc == ENG_OK; i++) {
		failed += (size_t)contact_sample(p, i, pos, xo, yo, rh, &r->calibration_clamped);
		if (++pos == p->L)
			pos = 0;
		/* Segment done: samples [i + 1 - L, i], of which the oldest is at pos. */
		if (done < p->nseg && i + 1 == done * p->hop + p->L) {
			if ((rc = eng_control_check(ctl)) == ENG_OK)
				rc = contact_segment(p, pos, r->spectrum_psd);
			done++;
		}
	}
	if (rc != ENG_OK)
		return rc;
	for (size_t k = 0; k < r->nspectrum; k++)
		r->spectrum_psd[k] /= p->in->nsensors;
	if (failed > n / 10) {
		why(reason, rlen, "the sensor distances fix no circle at %zu of %zu samples", failed, n);
		return ENG_EINVAL;
	}
	return ENG_OK;
}

/* The hitting frequency N0 of eq. 7.21-7.22, the peak of r's spectrum (segments of L at fs),
 * with the sign of the phase slope's frequency difference; only for a forward or backward whirl. */
static void contact_hitting(eng_whirlid_result *r, double fs, size_t L)
{
	if ((r->whole.regime != ENG_WHIRL_FORWARD && r->whole.regime != ENG_WHIRL_BACKWARD) ||
	    r->nspectrum <= 5)
		return;
	double kb = peak_bin(r->spectrum_psd, r->nspectrum, 3, (long)r->nspectrum - 2, 0);
	double n0 = kb * fs / (double)L;
	double sign = r->whole.frequency_difference_hz < 0 ? -1.0 : 1.0;
	r->spectrum_peak_hz = n0;
	r->spectrum_frequency_difference_hz = sign * n0;
	r->spectrum_whirl_speed_hz = r->whole.rotation_speed_hz - sign * n0;
}

int eng_whirlid_contact_sensors(const eng_whirlid_contact *in, const eng_whirlid_options *opt,
				const eng_control *ctl, eng_whirlid_result **out, char *reason,
				size_t reason_len)
{
	int rc = ENG_OK;
	accel_filtered a = {0};
	eng_whirlid_result *r = NULL;
	double *xo = NULL, *yo = NULL, *rh = NULL, *ph = NULL, *scratch = NULL;
	contact_cal cal = {0};
	contact_pass pass = {0};
	eng_whirlid_options o = opt_fill(opt);
	why(reason, reason_len, "%s", "");
	if (!out || !in) {
		why(reason, reason_len, "no input or result pointer");
		return ENG_EINVAL;
	}
	*out = NULL;
	if ((rc = check_options(&o, reason, reason_len)) || (rc = contact_check(in, reason, reason_len)))
		goto out;
	size_t n = in->n;
	double fs;
	if ((rc = time_base(in->time, n, &fs, reason, reason_len)))
		goto out;
	if (in->rotation_speed_hz == 0 && (rc = accel_prepare(in->accel, &o, ctl, &a, reason, reason_len)))
		goto out;
	r = result_alloc(ENG_WHIRLID_CONTACT_SENSORS);
	xo = samples_alloc(n);
	yo = samples_alloc(n);
	rh = samples_alloc(n);
	ph = samples_alloc(n);
	scratch = samples_alloc(n);
	if (!r || !xo || !yo || !rh || !ph || !scratch) {
		rc = ENG_ENOMEM;
		goto out;
	}
	r->sample_hz = fs;
	if ((in->ncalibration && (rc = contact_cal_init(in, &cal))) || (rc = eng_control_check(ctl)) ||
	    (rc = contact_pass_init(&pass, in, in->ncalibration ? &cal.tab : NULL, fs, &o, r)) ||
	    (rc = contact_circles(&pass, ctl, r, xo, yo, rh, reason, reason_len)))
		goto out;
	eng_control_progress(ctl, 0.4);
	/* eq. 7.27: the phase of the hole centre seen from the bit. */
	unwrap_phase_offset(xo, yo, n, 0, 0, ph);
	wid_core c = {.method = ENG_WHIRLID_CONTACT_SENSORS,
		      .n = n,
		      .t = in->time,
		      .vx = xo,
		      .vy = yo,
		      .ph = ph,
		      .w2 = a.w2,
		      .rh = rh,
		      .omega_given = TWO_PI * in->rotation_speed_hz,
		      .o = o,
		      .scratch = scratch};
	if ((rc = finish(&c, ctl, r)))
		goto out;
	contact_hitting(r, fs, pass.L);
	eng_control_progress(ctl, 1.0);
	*out = r;
	r = NULL;
out:
	accel_filtered_free(&a);
	free(xo);
	free(yo);
	free(rh);
	free(ph);
	free(scratch);
	contact_cal_free(&cal);
	contact_pass_free(&pass);
	eng_whirlid_result_free(r);
	return rc;
}
