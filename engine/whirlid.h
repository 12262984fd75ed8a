/* engine/whirlid.h: identification of bit whirl from downhole logs (thesis ch. 7): rotation
 * speed, whirl speed, whirl radius and regime from accelerometers (sec. 7.3) or contact
 * sensors (sec. 7.4), over the whole log and in windows along it.
 *
 * Signs follow the kinematics of eq. 5.1/7.1: the bit rotates at omega > 0 and its centre
 * whirls about the hole centre at Omega (negative: backward). Seen from the bit, every
 * bit-frame vector of the whirl (the bit-centre acceleration of eq. 7.10, the hole centre of
 * eq. 7.26) turns at Omega - omega; the "frequency difference" omega - Omega is therefore
 * minus the slope of its unwrapped phase. (Eq. 7.11a and 7.27 write the phase with the
 * opposite sign; eq. 7.5/7.10, from which they follow, fix it as here.)
 *
 * Ownership: inputs are borrowed plain structs; a result is allocated by the engine and freed
 * with eng_whirlid_result_free. Thread-safe (no global state but the FFT plan cache). */
#ifndef ENG_WHIRLID_H
#define ENG_WHIRLID_H

#include <stddef.h>

#include "eng.h"
#include "limits.h"
#include "whirl.h"

/* Its caps (ENG_WHIRLID_MAX_*, _MIN_SAMPLES, _REASON) are in limits.h. */

/* The regimes (eng_whirl_regime, eng_whirl_regime_name) are those of whirl.h, shared with
 * the lumped and finite element simulations: ENG_WHIRL_NONE (no whirl: radius below
 * min_whirl_radius_m, a vector that does not turn coherently, or Omega ~ 0),
 * ENG_WHIRL_FORWARD_SYNCHRONOUS (Omega = omega within sync_tolerance), ENG_WHIRL_FORWARD,
 * ENG_WHIRL_BACKWARD (Omega < 0). */

/* Tuning shared by both methods. Zero fields take the default in brackets. */
typedef struct {
	double window_s;	       /* windows along the log [duration / 8] */
	double min_whirl_radius_m;     /* below it the regime is none [1e-4 m] */
	double min_coherence;	       /* below it the regime is none [0.5] (see coherence) */
	double sync_tolerance;	       /* |omega - Omega| <= tol * omega is synchronous [0.05] */
	double spectrum_resolution_hz; /* Welch segment length 1 / resolution [0.1 Hz] */
	int filter_order;	       /* Butterworth order of each pass [4] */
	int trace_points;	       /* points of the returned time series [2000] */
	int average_bins;	       /* bins of one period for the time-domain average [128] */
} eng_whirlid_options;

/* Accelerometer channels (sec. 7.3, eq. 7.17), n samples each, m/s^2, on a uniform time base. */
typedef struct {
	size_t n;
	const double *time;	     /* s, increasing with a constant step (5 % tolerance) */
	const double *ax1, *ax2;     /* radial, at theta_c = 0 and 180 deg, radius R1 (eq. 7.8) */
	const double *ay;	     /* Y_b direction at the bit axis (eq. 7.10b) */
	double accelerometer_radius; /* R1, m > 0 */
	double lowpass_hz;	     /* cutoff of the zero-phase low-pass (sec. 7.3.5 (1), (2)) */
} eng_whirlid_accel;

/* Contact sensors on the bit gauge (sec. 7.4), n samples each. */
typedef struct {
	size_t n;
	const double *time;		/* s, as for the accelerometers */
	int nsensors;			/* >= 3 (eq. 7.24), <= ENG_WHIRLID_MAX_SENSORS */
	const double *const *sensor;	/* nsensors arrays: gauge-to-wall distance (m), or raw output */
	const double *angle;		/* nsensors angles alpha_i in the bit frame, rad, distinct */
	double bit_radius;		/* R_b, m > 0 */
	int ncalibration;		/* 0: sensor columns are distances; else >= 2 table points */
	const double *cal_output;	/* ncalibration raw outputs, strictly monotonic */
	const double *cal_distance;	/* ncalibration distances (m), strictly monotonic */
	double rotation_speed_hz;	/* > 0: the bit rotation speed; 0: from accel */
	const eng_whirlid_accel *accel; /* accelerometer channels of the same log (same time base),
					   used only when rotation_speed_hz == 0 */
} eng_whirlid_contact;

/* The whirl parameters over one stretch of log. */
typedef struct {
	double t_start, t_end;		/* s */
	double rotation_speed_hz;	/* omega / 2 pi */
	double frequency_difference_hz; /* (omega - Omega) / 2 pi from the phase slope */
	double whirl_speed_hz;		/* Omega / 2 pi, signed */
	/* Delta R. Accelerometers: eq. 7.13 with the median of eq. 7.14 after eq. 7.18; in a
	 * synchronous whirl the bit-centre acceleration is a constant in the bit frame that the
	 * offsets of eq. 7.18 cannot be told from, so there the means are kept and the radius
	 * includes the accelerometer offsets (contact sensors have no such limit). */
	double whirl_radius_m;
	double hole_radius_m; /* R_h (contact sensors; NAN for accelerometers) */
	/* |median(v e^{-i phi_fit(t)})| / median |v| of the bit-frame vector v against its
	 * fitted phase line (the median of each component), over the samples no shock touched:
	 * 1 for a clean whirl, ~0 for noise alone; medians, so that a few shocks the detector
	 * missed cannot dominate it as they dominate a mean of squares. */
	double coherence;
	eng_whirl_regime regime;
	/* 1 when the radius is the synchronous reading's (sec. 7.3.2 method 2, Fig. 7.3c: the
	 * bit-frame vector steady): it then includes the accelerometer offsets of eq. 7.17. */
	int radius_includes_offsets;
} eng_whirlid_window;

typedef enum { ENG_WHIRLID_ACCELEROMETERS, ENG_WHIRLID_CONTACT_SENSORS } eng_whirlid_method;

typedef struct {
	eng_whirlid_method method;
	eng_whirlid_window whole; /* the whole log */
	/* Cross-check from the spectrum: accelerometers, the signed peak of the spectrum of the
	 * bit-centre acceleration a_xb + i a_yb (its frequency is Omega - omega, method 1 of sec.
	 * 7.3.2, with the sign the complex signal keeps); contact sensors, the hitting frequency
	 * N0 = |omega - Omega| / 2 pi of eq. 7.21-7.22. */
	double spectrum_peak_hz;
	double spectrum_frequency_difference_hz; /* omega - Omega (Hz) from the peak */
	double spectrum_whirl_speed_hz;		 /* Omega (Hz) from the peak */
	double sample_hz;
	/* Autospectrum (Welch, Hann, one-sided PSD) of a_xb ((m/s^2)^2/Hz) for accelerometers, or
	 * the mean of the sensors' distance autospectra (m^2/Hz) for contact sensors. */
	size_t nspectrum;
	double *spectrum_hz, *spectrum_psd;
	/* Time series, decimated to at most trace_points: phase of the bit-frame vector (rad,
	 * unwrapped), its components (accelerometers: a_xb, a_yb filtered, offsets removed (eq.
	 * 7.18), m/s^2; contact sensors: the hole centre X_o, Y_o in the bit frame, m), the
	 * instantaneous rotation speed (eq. 7.9, Hz; NAN when given) and hole radius (m, contact). */
	size_t ntrace;
	double *trace_t, *trace_phase, *trace_x, *trace_y, *trace_rotation_hz, *trace_hole_radius;
	/* Time-domain average over the period 2 pi / |omega - Omega| (eq. 7.19-7.20) of the two
	 * components (mean removed; accelerometers: the low-pass gain divided out harmonic by
	 * harmonic, harmonics it cut below 50 % dropped) and, for accelerometers, the
	 * pseudo-trajectory of eq. 7.15 (m) integrated twice from the averaged period.
	 * nperiod_bins = 0 when synchronous or no whirl (no period). */
	int nperiod_bins;
	int periods_averaged; /* N of eq. 7.20 */
	double period_s;
	double *avg_x, *avg_y, *pseudo_x, *pseudo_y;
	/* Samples whose raw output lay outside the calibration table (clamped to its ends). */
	size_t calibration_clamped;
	/* Accelerometers: shocks found in the raw channels (a residual from the low-passed
	 * channel above 5 robust standard deviations, runs closer than a cutoff period merged),
	 * and the samples excluded from every statistic around them (the filter's spread). */
	size_t shocks_detected, samples_excluded;
	int nwindows;
	eng_whirlid_window *windows;
} eng_whirlid_result;

/* Accelerometer method (sec. 7.3). On ENG_OK *out is a new result (caller frees).
 * Errors (reason, when non-NULL, gets a sentence for the user):
 *   ENG_EINVAL: a missing channel (NULL), n < ENG_WHIRLID_MIN_SAMPLES, a non-finite sample,
 *     a time base not uniform, R1 <= 0, a cutoff not in (0, Nyquist), a log too short for the
 *     low-pass (fewer than 2 * eng_butter_padding samples), a non-positive mean centripetal
 *     term (ax2 - ax1 <= 0: channels swapped or the bit not rotating).
 *   ENG_ENOMEM, ENG_ECANCEL, ENG_ETIME. */
int eng_whirlid_accelerometers(const eng_whirlid_accel *in, const eng_whirlid_options *opt,
			       const eng_control *ctl, eng_whirlid_result **out, char *reason,
			       size_t reason_len);

/* Contact-sensor method (sec. 7.4): distances from the calibration (monotone piecewise-cubic,
 * Fritsch-Carlson), the least-squares circle of eq. 7.28-7.29 at every sample (hole centre in
 * the bit frame, hole radius eq. 7.25, whirl radius eq. 7.26), the frequency difference from
 * the phase of the hole centre (eq. 7.27) and the hitting frequency from the spectrum
 * (eq. 7.21-7.22). Errors as above, plus ENG_EINVAL for fewer than 3 or more than
 * ENG_WHIRLID_MAX_SENSORS sensors, an angle repeated (modulo 2 pi) or non-finite, a
 * calibration that is not strictly monotonic or has fewer than 2 points, a rotation speed
 * neither given nor obtainable from accel, sensors so placed that the circle is undetermined. */
int eng_whirlid_contact_sensors(const eng_whirlid_contact *in, const eng_whirlid_options *opt,
				const eng_control *ctl, eng_whirlid_result **out, char *reason,
				size_t reason_len);

void eng_whirlid_result_free(eng_whirlid_result *r);

/* The two-sided orbit spectrum of x + i y: eng_welch_orbit of spectrum.h (contract there), kept
 * under this name for its callers. The spectra of both methods are Welch's (spectrum.h). */
int eng_whirlid_orbit_spectrum(const double *x, const double *y, size_t n, double fs, double resolution_hz,
			       double **frequency_hz, double **psd, size_t *nout);

/* The calibration tables are interpolated by PCHIP (interp.h: eng_pchip_slopes, _eval). */
#include "interp.h"

#endif
