/* api/limits.h: every cap the api/ layer puts on a job request, one line each saying why
 * (SQLite's sqliteLimit.h habit). Every cap turns into a 4xx JSON error, never a crash. */
#ifndef API_LIMITS_H
#define API_LIMITS_H

/* Request body as the api sees it; the server caps the HTTP body first (server/limits.h).
 * 4 MB holds 2000 sections and 2000 components written verbosely with room to spare. */
#define API_MAX_BODY_BYTES (4u * 1024u * 1024u)

/* Nesting of objects and arrays: a model is 5 levels deep; 32 leaves room for future
 * kinds while keeping the parser's recursion (and a hostile "[[[[..." body) shallow. */
#define API_MAX_JSON_DEPTH 32
/* A word of an enumerated parameter: the longest ("distributed", "accelerometers") is 14
 * bytes; a longer string cannot be one and is refused as too long before it is compared. */
#define API_ENUM_MAX_LEN 32

/* Sections in a string: a 20 km string of 9.5 m joints is about 2100 joints, and no
 * analysis needs every joint; 2000 uniform sections is far past any real model. */
#define API_MAX_SECTIONS 2000

/* Components (stabilizers, subs, masses, sensors): same order as sections. */
#define API_MAX_COMPONENTS 2000

/* Natural frequencies asked of a modal job: 200 is far beyond the band of interest of a
 * drillstring (the thesis uses the first 4 to 7) and bounds the result size. */
#define API_MAX_MODES 200

/* Points of each mode shape: 5001 gives 4 m spacing on a 20 km string. */
#define API_MAX_SHAPE_POINTS	 5001
#define API_MIN_SHAPE_POINTS	 2 /* the two ends */
#define API_DEFAULT_SHAPE_POINTS 201
#define API_DEFAULT_MODES	 10

/* modes x shape_points: the shapes dominate the result; 2e5 numbers pairs keep a result
 * under about 8 MB of JSON. */
#define API_MAX_SHAPE_VALUES 200000

/* Upper end of the band searched by axial and torsional modal jobs (Hz): downhole sensors
 * sample at 1 to 2 kHz, so nothing above 1 kHz is ever compared with a measurement. */
#define API_MAX_FREQUENCY_BAR_HZ 1000.0

/* Total length of the modelled string: the deepest wells are about 12 km measured depth;
 * 20 km leaves a margin and keeps wave numbers times lengths in a sane range. */
#define API_MAX_STRING_LENGTH_M 20000.0

/* Diameters: no drilled hole is wider than 1.5 m (a 36 in conductor is 0.91 m). */
#define API_MAX_DIAMETER_M 1.5

/* Moduli and densities: beyond these no solid exists; the bound keeps products of them
 * with lengths and frequencies finite in double precision. */
#define API_MAX_MODULUS_PA    1e13
#define API_MAX_DENSITY_KG_M3 1e5

/* Any other quantity (stiffness, mass, damping, inertia...) in SI: a magnitude past 1e15
 * is a typing error, and keeping it there keeps every product finite. */
#define API_MAX_MAGNITUDE 1e15

/* A quantity string ("80000 lbf/in"): 64 bytes hold any number and unit with room. */
#define API_MAX_QUANTITY_CHARS 64

/* A name (section, component): eng_section.name is char[64]. */
#define API_MAX_NAME_CHARS 63

/* The job's label: shown in lists, not part of the cache key; 200 is a long sentence. */
#define API_MAX_LABEL_CHARS 200

/* Any other string value (an enum such as "clamped"): 64 is past the longest keyword. */
#define API_MAX_STRING_CHARS 64

/* Estimated work of one job (seconds on one core, see the kinds' cost functions): past
 * this the request is refused with 422 "too_costly" before it is queued. The server may
 * apply a smaller cap of its own. */
#define API_MAX_JOB_COST_S 600.0

/* ---- whirl.kinematics and whirl.lumped (kind_whirl.c defers to these) ---------------- */
/* cutters x points of whirl.kinematics: each sample carries 8 numbers, so 50000 samples
 * are about 8 MB of JSON (API_MAX_RESULT_BYTES is the backstop). */
#define API_MAX_WHIRL_PATH_VALUES 50000
#define API_DEFAULT_WHIRL_PATH_POINTS 721 /* half a degree of bit rotation per sample */
/* Values of a whirl.lumped sweep: Fig. 5.11-5.14 use fewer than 20; each is a simulation. */
#define API_MAX_WHIRL_SWEEP 200
/* Simulated time of whirl.lumped: the thesis' runs are 20 s; an hour of bit motion is far
 * past any steady state (the cost estimate limits it further). */
#define API_MAX_WHIRL_DURATION_S 3600.0
/* Stored samples of whirl.lumped: 4001 over the thesis' 20 s is 200 per second, 30 per
 * period of its 6.6 Hz backward whirl. */
#define API_DEFAULT_WHIRL_SAMPLES 4001
/* Bit rotation speed: drilling runs at 60-400 rpm, downhole motors to ~1000 rpm; 50 Hz
 * (3000 rpm) is past any bit. */
#define API_MAX_WHIRL_ROTATION_HZ 50.0

/* ---- whirl.fem (kind_whirl_fem.c defers to these) ----------------------------------- */
/* Simulated time: the thesis' FEM runs settle within a few seconds; 600 s of bit motion is
 * far past any steady state (the cost estimate limits it further). */
#define API_MAX_WHIRL_FEM_DURATION_S 600.0
#define API_MAX_WHIRL_FEM_ROTATION_HZ 50.0 /* 3000 rpm: past any bit */
/* Shortest element: 1 cm is far below a collar's diameter, where beam theory ends. */
#define API_MIN_WHIRL_FEM_ELEMENT_M 0.01
#define API_DEFAULT_WHIRL_FEM_SAMPLES 2001 /* 500 per second over a 4 s run */

/* ---- identify.* (kind_identify_whirl.c defers to these) ------------------------------ */
#define API_MAX_UPLOAD_ID_CHARS 128 /* a hex SHA-256 is 64; room for a prefix */
/* Low-pass cutoff: downhole accelerometers sample at 1 to 10 kHz, past 5 kHz filters nothing. */
#define API_MAX_LOWPASS_HZ 5000.0
#define API_MAX_WHIRLID_TRACE_POINTS 20000 /* each trace point is 6 numbers of JSON */

/* ---- response.*, shock_absorber, identify.surface (kind_bar.h and its kinds) ----------- */
#define RSP_MAX_POINTS	       20000 /* frequency points: 20000 x 3 numbers ~ 1 MB of JSON */
#define RSP_DEFAULT_POINTS     500 /* frequency points when not given */
#define RSP_MAX_FREQUENCY_HZ   1000.0 /* as API_MAX_FREQUENCY_BAR_HZ: nothing above 1 kHz is measured */
#define RSP_MAX_OUTPUT_SAMPLES 200000 /* time samples returned: ~4 MB of JSON */
#define RSP_MAX_WINDOW_S       3600.0 /* one hour of simulated time */
#define RSP_MAX_SERIES	       200000 /* samples of a given time series (the body cap binds first) */
#define RSP_MIN_TOL	       1e-8   /* below this the doubling checks chase round-off */
#define SHOCK_MAX_SUBS	       ENG_RSP_MAX_CANDIDATES /* the engine's own cap (response.h) */
#define SHOCK_MAX_BAND_POINTS  5000 /* rpm points of the operating band: each is a response solve */


/* Result JSON of one job: the shapes cap above keeps real results under 10 MB; this is the
 * backstop of the serialiser (and of the CSV tables). */
#define API_MAX_RESULT_BYTES (64u * 1024u * 1024u)

/* Canonical numbers keep 12 significant digits (DESIGN 4): enough to separate any two
 * physically different inputs, few enough that "12 in" and "304.8 mm" coincide. */
#define API_CANONICAL_DIGITS 12

/* torsional.stick_slip (kind_stickslip.c) and model.well */
#define API_MAX_SURVEY_STATIONS 20000 /* a station per metre of the longest string */
#define API_PI_CANONICAL 3.14159265359 /* pi at API_CANONICAL_DIGITS: "180 deg" as it is stored */
#define SS_MAX_DURATION_S 3600.0 /* one hour of simulated time; the cost cap binds well before */
#define SS_MAX_RPM 3000.0 /* 50 Hz: past any top drive */
#define SS_MAX_SAMPLES 200000 /* output samples the engine keeps: 5 series x 1.6 MB in memory */
#define SS_MAX_JSON_POINTS 20000 /* samples in the result JSON (decimated past it): ~2 MB */
#define SS_DEFAULT_SAMPLES 4000 /* output_interval when not given: duration / 4000 */
#define SS_MIN_TOLERANCE 1e-4 /* 10^4 cells per travel time: below it only the cost grows */
#define SS_MAX_STABILITY_MODES 8 /* modes of the stability analysis (engine cap 32) */

#endif
