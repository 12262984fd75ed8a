/* api/kind_whirl.c: kinds whirl.kinematics (thesis sec. 5.2: cutter paths, hole lobes,
 * overlap, rolling factor, velocities and accelerations) and whirl.lumped (sec. 5.3: the
 * bit-holewall contact model by RKF45 with its closed form, steady state, sweeps).
 *
 * Neither kind needs a drillstring model: the lumped model takes its mass and stiffness
 * from params. Hook for a drillstring (when the kind table lets whirl.lumped take an
 * optional model): with a model and without mass and stiffness, the first lateral mode of
 * the model (eng_modal_lateral, not rotating) gives them, referred to the bit displacement
 * (eng_whirl_lumped_from_mode).
 *
 * Canonical params (SI; frequencies in Hz as everywhere in the api, converted to rad/s for
 * the engine): every default filled, so that the stored request says what was computed. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "kinds.h"
#include "lateral.h"
#include "params.h"
#include "units.h"
#include "whirl.h"

/* The caps of this kind are in api/limits.h. */

static const double TWO_PI = 2.0 * M_PI;

/* ==== schemas and examples ========================================================= */

#define Q "[\"number\",\"string\"]"
static const api_param kin_cutter[] = {{"radius", API_P_QUANTITY, API_DIM_LENGTH,
					API_P_NULL_ABSENT | API_P_REQUIRED, 0, API_MAX_DIAMETER_M, 0, NULL,
					NULL, API_P_NOWHERE, "r_c, the cutter's distance from the bit axis"},
				       {"phase", API_P_QUANTITY, API_DIM_ANGLE, API_P_NULL_ABSENT, -1e3, 1e3,
					0, NULL, NULL, API_P_NOWHERE, "theta_c"},
				       API_PARAM_END};

/* whirl_radius, hole_radius and duration are null in the rows' form: normalise fills them
 * (Delta R from the radii, one bit revolution) and drops hole_radius. */
const api_param api_whirl_kin_params[] = {
    {"rotation_speed", API_P_QUANTITY, API_DIM_FREQUENCY, API_P_NULL_ABSENT | API_P_REQUIRED | API_P_LO_OPEN,
     0, API_MAX_WHIRL_ROTATION_HZ, 0, NULL, NULL, API_P_NOWHERE, "bit rotation speed omega"},
    {"whirl_speed", API_P_QUANTITY, API_DIM_FREQUENCY, API_P_NULL_ABSENT | API_P_REQUIRED, -1e4, 1e4, 0, NULL,
     NULL, API_P_NOWHERE,
     "whirl speed Omega of the bit centre about the hole centre, signed: negative is "
     "backward whirl"},
    {"whirl_radius", API_P_QUANTITY, API_DIM_LENGTH, API_P_NULL_DEFAULT, 0, API_MAX_DIAMETER_M, 0, NULL, NULL,
     API_P_NOWHERE, "whirl radius Delta R (eq. 5.1); or give hole_radius and bit_radius"},
    {"hole_radius", API_P_QUANTITY, API_DIM_LENGTH, API_P_NULL_DEFAULT | API_P_LO_OPEN, 0, API_MAX_DIAMETER_M,
     0, NULL, NULL, API_P_NOWHERE, "hole radius R_h, with bit_radius, instead of whirl_radius"},
    {"bit_radius", API_P_QUANTITY, API_DIM_LENGTH, API_P_NULL_DEFAULT | API_P_LO_OPEN, 0, API_MAX_DIAMETER_M,
     0, NULL, NULL, API_P_NOWHERE,
     "bit radius R_b: enables the rolling factor and sliding velocity (eq. "
     "5.14-5.17)"},
    {"blades", API_P_INT, API_DIM_NONE, 0, 0, 64, 0, NULL, NULL, API_P_NOWHERE,
     "cutter edges Z for the overlap condition eq. 5.7 (0: none)"},
    {"points", API_P_INT, API_DIM_NONE, 0, 2, API_MAX_WHIRL_PATH_VALUES, API_DEFAULT_WHIRL_PATH_POINTS, NULL,
     NULL, API_P_NOWHERE, "samples per path; cutters x points <= 50000"},
    {"duration", API_P_QUANTITY, API_DIM_TIME, API_P_NULL_DEFAULT | API_P_LO_OPEN, 0, 1e6, 0, NULL, NULL,
     API_P_NOWHERE, "time span of the paths (default: one bit revolution)"},
    {"cutters", API_P_ARRAY, API_DIM_NONE, API_P_REQUIRED, 1, ENG_WHIRL_MAX_CUTTERS, 0, NULL, kin_cutter,
     API_P_NOWHERE, "the cutters whose paths are traced"},
    API_PARAM_END};

const char api_whirl_kin_example[] =
    "{\"kind\":\"whirl.kinematics\",\"params\":{\"rotation_speed\":\"1 Hz\","
    "\"whirl_speed\":\"-4 Hz\",\"whirl_radius\":\"5 mm\",\"bit_radius\":\"120 mm\","
    "\"blades\":4,\"cutters\":[{\"radius\":\"115 mm\"},{\"radius\":\"80 mm\",\"phase\":\"90 "
    "deg\"},"
    "{\"radius\":\"40 mm\",\"phase\":\"180 deg\"}],\"points\":361}}";

const char api_whirl_lumped_example[] =
    "{\"kind\":\"whirl.lumped\",\"params\":{\"mass\":\"1095 kg\",\"stiffness\":\"213124.5 "
    "N/m\","
    "\"damping_ratio\":0.05,\"contact_stiffness\":\"1e7 N/m\",\"clearance\":\"5 mm\","
    "\"bit_radius\":\"100 mm\",\"friction\":0.3,\"rotation_speed\":\"0.4 Hz\","
    "\"unbalance_force\":\"1000 N\",\"duration\":\"20 s\"}}";
#undef Q

/* ==== shared readers ================================================================ */

static const char *str_or(const char *s)
{
	return s ? s : "";
}

/* -0 prints as "-0" in a table: show it as 0 */
static double nz(double x)
{
	return x == 0.0 ? 0.0 : x;
}

static double num(const json_t *o, const char *key)
{
	return json_number_value(json_object_get(o, key));
}

/* A JSON number, or null for what is not finite (jansson refuses NaN and infinities). */
static json_t *real_or_null(double x)
{
	return isfinite(x) ? json_real(x) : json_null();
}

/* Sets o[key] = v (stolen); records a failure (v NULL or memory) in *bad. */
static void put(json_t *o, const char *key, json_t *v, int *bad)
{
	if (!v || json_object_set_new(o, key, v) != 0)
		*bad = 1;
}

static void oom_error(api_error *err, const api_kind *k)
{
	api_error_set(err, 500, "engine_error", "", "%s: out of memory building the result", k->name);
}

static const char *kin_regime(double W, double w)
{
	/* the definitions of sec. 5.2.1 */
	if (W == 0.0)
		return "none";
	if (W < 0.0)
		return "backward";
	return fabs(W - w) <= 1e-9 * w ? "forward_synchronous" : "forward";
}

/* ==== whirl.kinematics ============================================================== */

/* The whirl radius of the rows' canonical form c: given, or hole_radius - bit_radius (both
 * needed, R_h >= R_b). 0 with *dR, or -1 with a 422. */
static int kin_whirl_radius(const json_t *c, double *dR, api_error *err)
{
	const json_t *wr = json_object_get(c, "whirl_radius"), *rh = json_object_get(c, "hole_radius"),
		     *rb = json_object_get(c, "bit_radius");
	if (json_is_number(wr) && json_is_number(rh)) {
		api_error_set(err, 422, "invalid_value", "params.hole_radius",
			      "give either params.whirl_radius or params.hole_radius (with "
			      "bit_radius), not both");
		return -1;
	}
	if (json_is_number(wr)) {
		*dR = json_number_value(wr);
		return 0;
	}
	if (!json_is_number(rh)) {
		api_error_set(err, 422, "missing_field", "params.whirl_radius",
			      "params.whirl_radius is required (or params.hole_radius and "
			      "params.bit_radius)");
		return -1;
	}
	if (!json_is_number(rb)) {
		api_error_set(err, 422, "missing_field", "params.bit_radius",
			      "params.hole_radius needs params.bit_radius (the whirl radius "
			      "is their difference)");
		return -1;
	}
	double Rh = json_number_value(rh), Rb = json_number_value(rb);
	if (!(Rh >= Rb)) {
		api_error_set(err, 422, "invalid_value", "params.hole_radius",
			      "params.hole_radius (%g m) must be at least params.bit_radius "
			      "(%g m)",
			      Rh, Rb);
		return -1;
	}
	*dR = api_round_sig(Rh - Rb);
	return 0;
}

int api_whirl_kin_normalise(const api_kind *k, const api_model *model, const json_t *params, json_t **canon,
			    api_error *err)
{
	api_path p;
	json_t *c = NULL;
	double dR;
	int rc = -1;
	(void)model;
	*canon = NULL;
	api_path_init(&p, "params");
	if (!params) {
		api_error_set(err, 422, "missing_field", "params",
			      "params are required: rotation_speed, whirl_speed, cutters and the "
			      "whirl radius");
		return -1;
	}
	if (api_params_read(k->params, params, &p, &c, NULL, err) != 0 || kin_whirl_radius(c, &dR, err) != 0)
		goto out;
	long n = (long)json_array_size(json_object_get(c, "cutters")) *
		 (long)json_integer_value(json_object_get(c, "points"));
	if (n > API_MAX_WHIRL_PATH_VALUES) {
		api_error_set(err, 422, "limit_exceeded", "params.points",
			      "cutters x points is %ld; at most %d path samples are returned (lower "
			      "params.points)",
			      n, API_MAX_WHIRL_PATH_VALUES);
		goto out;
	}
	/* one bit revolution unless given; the canonical form has the radius, not the radii */
	double f = json_number_value(json_object_get(c, "rotation_speed"));
	json_t *dur = json_object_get(c, "duration");
	if (json_object_set_new(c, "whirl_radius", json_real(dR)) != 0 ||
	    (json_is_null(dur) &&
	     json_object_set_new(c, "duration", json_real(api_round_sig(1.0 / f))) != 0) ||
	    json_object_del(c, "hole_radius") != 0) {
		api_error_set(err, 500, "out_of_memory", "params", "out of memory reading params");
		goto out;
	}
	*canon = c;
	c = NULL;
	rc = 0;
out:
	json_decref(c);
	return rc;
}

double api_whirl_kin_cost(const api_kind *k, const api_model *model, const json_t *canon)
{
	/* closed forms: ~1e-7 s per sample and cutter, plus serialising 8 numbers each
	 * (bench/bench_cost.c: 2.8 us a sample; 2 us ran 1.0 to 2.0x low) */
	double n = (double)json_array_size(json_object_get(canon, "cutters")) *
		   (double)json_integer_value(json_object_get(canon, "points"));
	(void)k;
	(void)model;
	return 1e-3 + n * 2.8e-6;
}

static json_t *kin_path_json(const eng_whirl_path *q, int n)
{
	json_t *o = json_object();
	int bad = !o;
	if (bad)
		return NULL;
	put(o, "cutter_radius_m", json_real(q->cutter_radius), &bad);
	put(o, "phase_rad", json_real(q->phase), &bad);
	put(o, "x_m", api_json_doubles(q->x, n, 1.0), &bad);
	put(o, "y_m", api_json_doubles(q->y, n, 1.0), &bad);
	put(o, "vx_m_s", api_json_doubles(q->vx, n, 1.0), &bad);
	put(o, "vy_m_s", api_json_doubles(q->vy, n, 1.0), &bad);
	put(o, "speed_m_s", api_json_doubles(q->speed, n, 1.0), &bad);
	put(o, "ax_m_s2", api_json_doubles(q->ax, n, 1.0), &bad);
	put(o, "ay_m_s2", api_json_doubles(q->ay, n, 1.0), &bad);
	put(o, "acceleration_m_s2", api_json_doubles(q->accel, n, 1.0), &bad);
	put(o, "radius_min_m", json_real(q->radius_min), &bad);
	put(o, "radius_max_m", json_real(q->radius_max), &bad);
	put(o, "follows", q->follows >= 0 ? json_integer(q->follows) : json_null(), &bad);
	if (bad) {
		json_decref(o);
		return NULL;
	}
	return o;
}

int api_whirl_kin_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
		      api_error *err)
{
	const api_model *model = ctx->model;
	const eng_control *ctl = ctx->ctl;
	const json_t *cv = json_object_get(canon, "cutters");
	size_t nc = json_array_size(cv);
	eng_whirl_cutter cut[ENG_WHIRL_MAX_CUTTERS];
	eng_whirl_kin_result r;
	json_t *res = NULL, *paths = NULL;
	int rc = -1, bad = 0, st;
	(void)model;
	*result = NULL;
	memset(&r, 0, sizeof r);
	if (nc < 1 || nc > ENG_WHIRL_MAX_CUTTERS) {
		api_error_set(err, 422, "invalid_value", "params.cutters", "params.cutters is empty");
		goto out;
	}
	for (size_t i = 0; i < nc; i++) {
		cut[i].radius = num(json_array_get(cv, i), "radius");
		cut[i].phase = num(json_array_get(cv, i), "phase");
	}
	const json_t *rb = json_object_get(canon, "bit_radius");
	double w = TWO_PI * num(canon, "rotation_speed"), W = TWO_PI * num(canon, "whirl_speed");
	eng_whirl_kin_params kp = {
	    .motion = {w, W, num(canon, "whirl_radius")},
	    .bit_radius = json_is_number(rb) ? json_number_value(rb) : 0.0,
	    .blades = (int)json_integer_value(json_object_get(canon, "blades")),
	    .ncutters = (int)nc,
	    .cutters = cut,
	    .duration = num(canon, "duration"),
	    .npoints = (int)json_integer_value(json_object_get(canon, "points")),
	};
	if ((st = eng_whirl_kinematics(&kp, ctl, &r)) != ENG_OK) {
		api_error_engine(err, st, k->name);
		goto out;
	}
	if (!(res = json_object()) || !(paths = json_array()))
		goto oom;
	for (int i = 0; i < r.npaths; i++)
		if (json_array_append_new(paths, kin_path_json(&r.paths[i], r.npoints)) != 0)
			goto oom;
	put(res, "paths", paths, &bad);
	paths = NULL;
	put(res, "time_s", api_json_doubles(r.time, r.npoints, 1.0), &bad);
	put(res, "hole_lobes", json_real(r.hole_lobes), &bad);
	put(res, "hole_lobes_integer", json_boolean(r.hole_lobes_integer), &bad);
	put(res, "speed_ratio", json_real(r.speed_ratio), &bad);
	put(res, "regime", json_string(kin_regime(W, w)), &bad);
	put(res, "overlap",
	    json_pack("{s:i,s:b,s:o}", "blades", kp.blades, "satisfied", r.overlap, "n",
		      r.overlap ? json_integer(r.overlap_n) : json_null()),
	    &bad);
	put(res, "rolling_factor", real_or_null(r.rolling_factor), &bad);
	put(res, "sliding_velocity_m_s", real_or_null(r.sliding_velocity), &bad);
	put(res, "no_slip_whirl_speed_hz", real_or_null(r.no_slip_whirl_speed / TWO_PI), &bad);
	put(res, "bending_frequency_hz", json_real(r.bending_frequency / TWO_PI), &bad);
	put(res, "units",
	    json_pack("{s:s,s:s,s:s,s:s,s:s}", "x_m", "m, hole frame (eq. 5.1)", "speed_m_s",
		      "m/s (eq. 5.21)", "acceleration_m_s2", "m/s2 (eq. 5.22)", "hole_lobes",
		      "eq. 5.9, |Omega/omega - 1|", "follows",
		      "index of the cutter whose path this one retraces (eq. 5.6b), or null"),
	    &bad);
	if (bad)
		goto oom;
	*result = res;
	res = NULL;
	rc = 0;
	goto out;
oom:
	oom_error(err, k);
out:
	json_decref(paths);
	json_decref(res);
	eng_whirl_kin_result_free(&r);
	return rc;
}

int api_whirl_kin_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err)
{
	static const char *const cols[] = {"x_m",	"y_m",	   "vx_m_s",  "vy_m_s",
					   "speed_m_s", "ax_m_s2", "ay_m_s2", "acceleration_m_s2"};
	const json_t *paths = json_object_get(result, "paths"), *t = json_object_get(result, "time_s");
	size_t i;
	json_t *q;
	if (!json_is_array(paths) || !json_is_array(t)) {
		api_error_set(err, 422, "invalid_value", "paths", "the result has no paths");
		return -1;
	}
	api_buf_printf(b, "cutter,cutter_radius_m,time_s");
	for (size_t c = 0; c < sizeof cols / sizeof cols[0]; c++)
		api_buf_printf(b, ",%s", cols[c]);
	api_buf_printf(b, "\n");
	json_array_foreach(paths, i, q)
	{
		double rc = json_number_value(json_object_get(q, "cutter_radius_m"));
		for (size_t s = 0; s < json_array_size(t) && !b->failed; s++) {
			api_buf_printf(b, "%zu,%.12g,%.12g", i, rc, json_number_value(json_array_get(t, s)));
			for (size_t c = 0; c < sizeof cols / sizeof cols[0]; c++)
				api_buf_printf(
				    b, ",%.12g",
				    nz(json_number_value(json_array_get(json_object_get(q, cols[c]), s))));
			api_buf_printf(b, "\n");
		}
	}
	if (b->failed) {
		api_error_set(err, 500, "engine_error", "", "%s: the table is too large", k->name);
		return -1;
	}
	return 0;
}

/* ==== whirl.lumped ================================================================== */

/* The parameters (SI; rotation speed in Hz). With a drillstring model the first lateral mode
 * gives mass and stiffness (API_P_NOT_WITH_MODEL). */
#define LQ(key, dim, flags, lo, hi, def, doc)                                                                \
	{key, API_P_QUANTITY, dim, API_P_NULL_ABSENT | (flags), lo, hi, def, NULL, NULL, API_P_NOWHERE, doc}
#define REQ API_P_REQUIRED
#define OPEN API_P_LO_OPEN

static const char *const SWEEP_WORDS[] = {"friction", "rotation_speed", NULL};
static const api_param_ext on_friction = {.when_on = "parameter", .on_words = SWEEP_WORDS, .when = 1,
					  .required_when = 1},
			   on_rotation = {.when_on = "parameter", .on_words = SWEEP_WORDS, .when = 2,
					  .required_when = 2};
static const api_param friction_item[] = {
    {"values", API_P_QUANTITY, API_DIM_NONE, 0, 0, 2.0, 0, NULL, NULL, API_P_NOWHERE, "a friction coefficient"},
    API_PARAM_END};
static const api_param rotation_item[] = {
    {"values", API_P_QUANTITY, API_DIM_FREQUENCY, OPEN, 0, API_MAX_WHIRL_ROTATION_HZ, 0, NULL, NULL,
     API_P_NOWHERE, "a rotation speed"},
    API_PARAM_END};
static const api_param sweep_rows[] = {
    {"parameter", API_P_ENUM, API_DIM_NONE, REQ, 0, API_MAX_STRING_CHARS, 0, SWEEP_WORDS, NULL, API_P_NOWHERE,
     "the parameter swept"},
    {"values", API_P_LIST, API_DIM_NONE, API_P_EXT, 1, API_MAX_WHIRL_SWEEP, 0, API_P_MORE(on_friction),
     friction_item, API_P_NOWHERE, "its values"},
    {"values", API_P_LIST, API_DIM_NONE, API_P_EXT, 1, API_MAX_WHIRL_SWEEP, 0, API_P_MORE(on_rotation),
     rotation_item, API_P_NOWHERE, "its values"},
    API_PARAM_END};

/* critical_friction.max > min */
static int critical_check(const api_param *row, api_pctx *c, api_path *p, api_error *err)
{
	double lo = num(c->canon, "min"), hi = num(c->canon, "max");
	if (hi > lo)
		return 0;
	size_t old = api_path_key(p, "max");
	api_error_set(err, 422, "invalid_value", p->s, "%s (%g) must be greater than min (%g)", p->s, hi, lo);
	api_path_pop(p, old);
	return -1;
}
static const api_param_ext critical_ext = {.check = critical_check};
static const api_param critical_rows[] = {
    LQ("min", API_DIM_NONE, REQ, 0, 2.0, 0, "a friction that does not give backward whirl"),
    LQ("max", API_DIM_NONE, REQ | OPEN, 0, 2.0, 0, "a friction that does"),
    LQ("tolerance", API_DIM_NONE, 0, 1e-6, 1.0, 0.005, "bisection tolerance on the friction"),
    API_PARAM_END_CHECK(critical_ext)};

const api_param api_whirl_lumped_params[] = {
    LQ("mass", API_DIM_MASS, REQ | OPEN | API_P_NOT_WITH_MODEL, 0, API_MAX_MAGNITUDE, 0,
       "modal mass M of the first lateral mode, referred to the bit displacement (eq. 5.23); "
       "with a model: its first lateral mode's"),
    LQ("stiffness", API_DIM_STIFFNESS, REQ | OPEN | API_P_NOT_WITH_MODEL, 0, API_MAX_MAGNITUDE, 0,
       "modal stiffness K; with a model: its first lateral mode's"),
    LQ("damping_ratio", API_DIM_NONE, 0, 0, 2.0, 0.05, "modal damping ratio: C = 2 zeta sqrt(K M)"),
    LQ("contact_stiffness", API_DIM_STIFFNESS, REQ | OPEN, 0, API_MAX_MAGNITUDE, 0,
       "hole wall stiffness K_c (eq. 5.24)"),
    LQ("clearance", API_DIM_LENGTH, REQ, 0, API_MAX_DIAMETER_M, 0, "deadband Delta r between bit gauge and wall"),
    LQ("bit_radius", API_DIM_LENGTH, REQ | OPEN, 0, API_MAX_DIAMETER_M / 2, 0, "R_b (eq. 5.28)"),
    LQ("friction", API_DIM_NONE, REQ, 0, 2.0, 0, "Coulomb friction coefficient mu_c (eq. 5.27)"),
    LQ("rotation_speed", API_DIM_FREQUENCY, REQ | OPEN, 0, API_MAX_WHIRL_ROTATION_HZ, 0, "omega"),
    LQ("unbalance_force", API_DIM_FORCE, REQ, 0, API_MAX_MAGNITUDE, 0,
       "m_b e omega^2 (eq. 5.30), along the bit's x axis"),
    LQ("duration", API_DIM_TIME, OPEN, 0, API_MAX_WHIRL_DURATION_S, 20.0, "simulated time from rest"),
    LQ("rtol", API_DIM_NONE, 0, 1e-10, 1e-3, 1e-6, "RKF45 relative tolerance"),
    LQ("settle_fraction", API_DIM_NONE, 0, 0.05, 0.9, 0.25, "last part of the run analysed for the steady state"),
    {"output_points", API_P_INT, API_DIM_NONE, 0, 2, ENG_WHIRL_MAX_SAMPLES, API_DEFAULT_WHIRL_SAMPLES, NULL, NULL,
     API_P_NOWHERE, "stored samples of time_s, x_m, y_m"},
    /* absent: null in the canonical form, the engine's 1e-3 R_b omega (which follows omega
     * through a rotation sweep) */
    {"slip_velocity", API_P_QUANTITY, API_DIM_VELOCITY, API_P_NULL_DEFAULT | OPEN, 0, 10.0, 0, NULL, NULL,
     API_P_NOWHERE, "regularisation of the friction sign (eq. 5.28), S = tanh(v/slip_velocity); default "
		    "1e-3 R_b omega"},
    {"sweep", API_P_OBJECT, API_DIM_NONE, API_P_NULL_DEFAULT, 0, 0, 0, NULL, sweep_rows, API_P_NOWHERE,
     "steady state for each value over these params (Fig. 5.11-5.14); the CSV of the result is then the "
     "sweep table"},
    {"critical_friction", API_P_OBJECT, API_DIM_NONE, API_P_NULL_DEFAULT, 0, 0, 0, NULL, critical_rows,
     API_P_NOWHERE,
     "bisect for the friction above which backward whirl sets in: min must not give backward whirl, max "
     "must"},
    API_PARAM_END};
#undef LQ
#undef REQ
#undef OPEN

/* Engine parameters from canonical params (mass and stiffness may be absent: model hook). */
static void lp_params(const json_t *c, eng_whirl_lumped_params *p)
{
	memset(p, 0, sizeof *p);
	p->mass = num(c, "mass");
	p->stiffness = num(c, "stiffness");
	p->damping_ratio = num(c, "damping_ratio");
	p->contact_stiffness = num(c, "contact_stiffness");
	p->clearance = num(c, "clearance");
	p->bit_radius = num(c, "bit_radius");
	p->friction = num(c, "friction");
	p->rotation_speed = TWO_PI * num(c, "rotation_speed");
	p->unbalance_force = num(c, "unbalance_force");
	p->duration = num(c, "duration");
	p->rtol = num(c, "rtol");
	p->settle_fraction = num(c, "settle_fraction");
	p->slip_velocity = num(c, "slip_velocity");
	p->output_points = (int)json_integer_value(json_object_get(c, "output_points"));
}

int api_whirl_lumped_normalise(const api_kind *k, const api_model *model, const json_t *params,
			       json_t **canon, api_error *err)
{
	api_path p;
	json_t *c = NULL;
	int rc = -1;
	*canon = NULL;
	api_path_init(&p, "params");
	if (!params) {
		api_error_set(err, 422, "missing_field", "params",
			      "params are required (mass, stiffness, contact_stiffness, clearance, "
			      "bit_radius, friction, rotation_speed, unbalance_force)");
		return -1;
	}
	if (api_params_read_model(k->params, model, params, &p, &c, NULL, err) != 0)
		return -1;
	/* the engine's own domain checks and its step cap, before the job is queued (with a
	 * model, mass and stiffness are only known at run time, which checks again) */
	eng_whirl_lumped_params ep;
	lp_params(c, &ep);
	int st = model ? ENG_OK : eng_whirl_lumped_check(&ep);
	if (st == ENG_ERANGE) {
		api_error_set(err, 422, "too_costly", "params.duration",
			      "params.duration: %g s of simulation at the contact frequency %.3g Hz "
			      "needs more than %ld integration steps",
			      ep.duration, sqrt((ep.stiffness + ep.contact_stiffness) / ep.mass) / TWO_PI,
			      (long)ENG_WHIRL_MAX_STEPS);
		goto out;
	} else if (st != ENG_OK) {
		api_error_set(err, 422, "invalid_value", "params", "params: %s", eng_strerror(st));
		goto out;
	}
	*canon = c;
	c = NULL;
	rc = 0;
out:
	json_decref(c);
	return rc;
}

/* Steps of one simulation (explicit RKF45 is held by its stability limit, about 2.5/h):
 * the contact frequency omega2, or the friction's stiffness near rolling, mu N /(M v_slip)
 * with N the closed form's contact force (or the unbalance force), whichever is larger.
 * Measured (Dec 2026, 2-core build machine): 0.5 us per step; the estimate takes 0.8 us
 * (bench/bench_cost.c: 1 us made a 20 s run 0.45 of its estimate). */
static double lp_sim_cost(const eng_whirl_lumped_params *p)
{
	eng_whirl_closed_form cf;
	double w2 = sqrt((p->stiffness + p->contact_stiffness) / p->mass), N = p->unbalance_force;
	if (eng_whirl_closed_form_solve(p, &cf) == ENG_OK && cf.contact_force > N)
		N = cf.contact_force;
	double v = p->slip_velocity > 0 ? p->slip_velocity : 1e-3 * p->bit_radius * p->rotation_speed;
	double lf = p->friction * N / (p->mass * v);
	return p->duration * fmax(w2, lf) / 2.5 * 0.8e-6;
}

double api_whirl_lumped_cost(const api_kind *k, const api_model *model, const json_t *canon)
{
	eng_whirl_lumped_params p;
	const json_t *sw = json_object_get(canon, "sweep"), *cr = json_object_get(canon, "critical_friction");
	(void)k;
	lp_params(canon, &p);
	double cost = 1e-3;
	if (model) {
		/* first lateral mode of the model: about a modal.lateral job of one mode; a
		 * typical BHA needs the mass and stiffness of a 2000 kg, 2e5 N/m mode */
		cost += 0.05 + 1e-4 * (model->m.nsections + model->m.ncomponents);
		p.mass = 1000.0;
		p.stiffness = 2e5;
	}
	cost += lp_sim_cost(&p);
	const json_t *vals = json_object_get(sw, "values");
	int fr = json_is_object(sw) &&
		 strcmp(str_or(json_string_value(json_object_get(sw, "parameter"))), "friction") == 0;
	for (size_t i = 0; i < json_array_size(vals); i++) {
		eng_whirl_lumped_params q = p;
		double x = json_number_value(json_array_get(vals, i));
		if (fr)
			q.friction = x;
		else
			q.rotation_speed = TWO_PI * x;
		cost += lp_sim_cost(&q);
	}
	if (json_is_object(cr)) {
		eng_whirl_lumped_params q = p;
		double lo = num(cr, "min"), hi = num(cr, "max"), tol = num(cr, "tolerance");
		q.friction = hi; /* the costliest of the bisection's simulations */
		cost += (2.0 + ceil(log2(fmax((hi - lo) / tol, 1.0)))) * lp_sim_cost(&q);
	}
	return cost;
}

/* The lumped mass and stiffness from the model's first lateral mode (the hook). */
static int lp_from_model(const api_kind *k, const api_model *model, const eng_control *ctl,
			 eng_whirl_lumped_params *p, double *f1_hz, api_error *err)
{
	eng_lateral_params lp;
	eng_modal_result *mr = NULL;
	int st, rc = -1;
	memset(&lp, 0, sizeof lp);
	lp.modes = 1;
	lp.shape_points = 2; /* the two ends: the bit is the last point */
	lp.rpm = 0.0;	     /* the planar mode, as the thesis' FE modal analysis (sec. 5.3.3) */
	lp.wob = 0.0;
	lp.axial_load = ENG_LOAD_UNIFORM;
	st = eng_modal_lateral(&model->m, &lp, ctl, &mr, NULL);
	if (st != ENG_OK) {
		api_error_engine(err, st, k->name);
		goto out;
	}
	if (mr->nmodes < 1 || eng_whirl_lumped_from_mode(&mr->modes[0], p) != ENG_OK) {
		api_error_set(err, 422, "invalid_value", "model",
			      "%s: the model's first lateral mode does not move the bit, so it "
			      "gives no lumped mass and stiffness at the bit",
			      k->name);
		goto out;
	}
	*f1_hz = mr->modes[0].frequency_hz;
	rc = 0;
out:
	eng_modal_result_free(mr);
	return rc;
}

static json_t *lp_closed_form_json(const eng_whirl_closed_form *cf)
{
	return json_pack("{s:f,s:f,s:f,s:f,s:f,s:b}", "whirl_speed_hz", cf->whirl_speed / TWO_PI,
			 "whirl_radius_m", cf->whirl_radius, "omega1_hz", cf->omega1 / TWO_PI,
			 "max_backward_whirl_speed_hz", cf->omega2 / TWO_PI, "contact_force_n",
			 cf->contact_force, "in_contact", cf->in_contact);
}

/* ---- What every whirl simulation result carries (docs/API-results.md 3) ----------------
 * A penetration past WHIRL_MAX_PENETRATION of the clearance means the wall is too soft for
 * the answer to be physical (a rock wall yields micrometres, not a tenth of the gap); an
 * orbit is drawn smooth from WHIRL_MIN_SAMPLES_PER_CYCLE samples per whirl cycle (a circle
 * of 64 chords is within 0.12 % of its radius); the raised grid stops at
 * WHIRL_MAX_AUTO_SAMPLES (four arrays of 50001 numbers: about 4 MB of JSON). */
#define WHIRL_MAX_PENETRATION	    0.10
#define WHIRL_MIN_SAMPLES_PER_CYCLE 64
#define WHIRL_MAX_AUTO_SAMPLES	    50001

int api_whirl_points(int asked, double duration, double fast_hz)
{
	double need = ceil(WHIRL_MIN_SAMPLES_PER_CYCLE * duration * fast_hz) + 1.0;
	if (!(need > asked))
		return asked;
	return need < WHIRL_MAX_AUTO_SAMPLES ? (int)need : WHIRL_MAX_AUTO_SAMPLES;
}

static int warn(json_t *warnings, const char *code, const char *msg)
{
	return json_array_append_new(warnings, json_pack("{s:s,s:s}", "code", code, "message", msg)) != 0;
}

int api_whirl_sim_checks(json_t *sim, json_t *warnings, const struct eng_whirl_simulation *s, double clearance,
			 double hole_radius)
{
	int bad = 0;
	double pen = 0, spc = NAN;
	char msg[320];
	for (int i = 0; i < s->nsamples; i++)
		pen = fmax(pen, hypot(s->x[i], s->y[i]) - clearance);
	double f = fabs(s->whirl_speed) / TWO_PI;
	if (s->nsamples > 1 && f > 0 && s->regime != ENG_WHIRL_NONE)
		spc = (s->nsamples - 1) / ((s->time[s->nsamples - 1] - s->time[0]) * f);
	put(sim, "clearance_m", json_real(clearance), &bad);
	put(sim, "hole_radius_m", real_or_null(hole_radius), &bad);
	put(sim, "max_penetration_m", json_real(pen), &bad);
	put(sim, "samples_per_whirl_cycle", real_or_null(spc), &bad);
	if (!bad && clearance > 0 && pen > WHIRL_MAX_PENETRATION * clearance) {
		snprintf(msg, sizeof msg,
			 "the bit goes %.3g mm into the wall, %.0f %% of the %.3g mm clearance (more than %.0f %%): "
			 "the contact stiffness is too soft for the answer to be physical; raise it",
			 pen * 1e3, 100 * pen / clearance, clearance * 1e3, 100 * WHIRL_MAX_PENETRATION);
		bad |= warn(warnings, "contact_too_soft", msg);
	}
	if (!bad && isfinite(spc) && spc < WHIRL_MIN_SAMPLES_PER_CYCLE) {
		snprintf(msg, sizeof msg,
			 "%.1f stored samples per whirl cycle (fewer than %d): the orbit is drawn as a polygon; "
			 "raise params.output_points or shorten params.duration",
			 spc, WHIRL_MIN_SAMPLES_PER_CYCLE);
		bad |= warn(warnings, "coarse_orbit", msg);
	}
	return bad ? -1 : 0;
}

static json_t *lp_simulation_json(const eng_whirl_simulation *s, const eng_whirl_lumped_params *p,
				  json_t *warnings)
{
	json_t *o = json_object();
	int bad = !o;
	if (bad)
		return NULL;
	put(o, "regime", json_string(eng_whirl_regime_name(s->regime)), &bad);
	put(o, "whirl_speed_hz", json_real(s->whirl_speed / TWO_PI), &bad);
	put(o, "whirl_radius_m", json_real(s->whirl_radius), &bad);
	put(o, "steady", json_boolean(s->steady), &bad);
	put(o, "contact", json_boolean(s->contact), &bad);
	put(o, "contact_fraction", json_real(s->contact_fraction), &bad);
	put(o, "radius_min_m", json_real(s->radius_min), &bad);
	put(o, "radius_max_m", json_real(s->radius_max), &bad);
	put(o, "window_start_s", json_real(s->window_start), &bad);
	put(o, "steps", json_integer(s->ode.naccept), &bad);
	put(o, "rejected_steps", json_integer(s->ode.nreject), &bad);
	put(o, "time_s", api_json_doubles(s->time, s->nsamples, 1.0), &bad);
	put(o, "x_m", api_json_doubles(s->x, s->nsamples, 1.0), &bad);
	put(o, "y_m", api_json_doubles(s->y, s->nsamples, 1.0), &bad);
	json_t *sp = api_orbit_spectrum_json(s->time, s->x, s->y, s->nsamples, s->window_start);
	if (sp)
		put(o, "spectrum", sp, &bad);
	/* eq. 5.24: the wall's normal force K_c (r - Delta r) in contact, 0 out of it */
	double *fc = api_malloc(sizeof(double) * (size_t)(s->nsamples ? s->nsamples : 1));
	for (int i = 0; fc && i < s->nsamples; i++)
		fc[i] = p->contact_stiffness * fmax(hypot(s->x[i], s->y[i]) - p->clearance, 0.0);
	put(o, "contact_force_n", fc ? api_json_doubles(fc, (size_t)s->nsamples, 1.0) : NULL, &bad);
	api_free(fc);
	if (!bad && api_whirl_sim_checks(o, warnings, s, p->clearance, p->bit_radius + p->clearance) != 0)
		bad = 1;
	if (bad) {
		json_decref(o);
		return NULL;
	}
	return o;
}

static json_t *lp_sweep_json(const eng_whirl_sweep_result *r)
{
	json_t *o = json_object(), *reg = json_array(), *ste = json_array(), *con = json_array();
	int bad = !o || !reg || !ste || !con;
	int rot = r->parameter == ENG_WHIRL_SWEEP_ROTATION_SPEED;
	for (int i = 0; !bad && i < r->n; i++) {
		bad |= json_array_append_new(reg, json_string(eng_whirl_regime_name(r->regime[i])));
		bad |= json_array_append_new(ste, json_boolean(r->steady[i]));
		bad |= json_array_append_new(con, json_boolean(r->contact[i]));
	}
	if (!o) {
		json_decref(reg);
		json_decref(ste);
		json_decref(con);
		return NULL;
	}
	put(o, "parameter", json_string(rot ? "rotation_speed" : "friction"), &bad);
	put(o, rot ? "rotation_speed_hz" : "friction",
	    api_json_doubles(r->values, r->n, rot ? 1.0 / TWO_PI : 1.0), &bad);
	put(o, "regime", reg, &bad);
	put(o, "steady", ste, &bad);
	put(o, "contact", con, &bad);
	put(o, "whirl_speed_hz", api_json_doubles(r->whirl_speed, r->n, 1.0 / TWO_PI), &bad);
	put(o, "whirl_radius_m", api_json_doubles(r->whirl_radius, r->n, 1.0), &bad);
	put(o, "closed_form_whirl_speed_hz", api_json_doubles(r->closed_form_speed, r->n, 1.0 / TWO_PI),
	    &bad);
	put(o, "closed_form_whirl_radius_m", api_json_doubles(r->closed_form_radius, r->n, 1.0), &bad);
	if (r->critical_index > 0)
		put(o, "critical_friction_between",
		    json_pack("[f,f]", r->values[r->critical_index - 1], r->values[r->critical_index]), &bad);
	else
		put(o, "critical_friction_between", json_null(), &bad);
	if (bad) {
		json_decref(o);
		return NULL;
	}
	return o;
}

int api_whirl_lumped_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
			 api_error *err)
{
	const api_model *model = ctx->model;
	const eng_control *ctl = ctx->ctl;
	eng_whirl_lumped_params p;
	eng_whirl_lumped_result r;
	eng_whirl_sweep_result sr;
	json_t *res = NULL, *warnings = NULL;
	double f1 = NAN;
	int rc = -1, bad = 0, st;
	*result = NULL;
	memset(&r, 0, sizeof r);
	memset(&sr, 0, sizeof sr);
	lp_params(canon, &p);
	if (model && lp_from_model(k, model, ctl, &p, &f1, err) != 0)
		goto out;
	/* at least 64 stored samples per cycle of the fastest motion (the engine's grid: the
	 * larger of the rotation and omega2, which bounds the backward whirl, eq. 5.40) */
	eng_whirl_closed_form cf0;
	if (eng_whirl_closed_form_solve(&p, &cf0) == ENG_OK)
		p.output_points =
		    api_whirl_points(p.output_points, p.duration, fmax(cf0.omega2, p.rotation_speed) / TWO_PI);
	if (!(warnings = json_array()))
		goto oom;
	if ((st = eng_whirl_lumped_run(&p, ctl, &r)) != ENG_OK) {
		api_error_engine(err, st, k->name);
		goto out;
	}
	if (!(res = json_object()))
		goto oom;
	put(res, "closed_form", lp_closed_form_json(&r.closed_form), &bad);
	put(res, "simulation", lp_simulation_json(&r.simulation, &p, warnings), &bad);
	put(res, "warnings", warnings, &bad);
	warnings = NULL;
	put(res, "lumped_model",
	    json_pack("{s:f,s:f,s:f,s:s,s:o}", "mass_kg", p.mass, "stiffness_n_m", p.stiffness,
		      "damping_n_s_m", 2.0 * p.damping_ratio * sqrt(p.mass * p.stiffness), "source",
		      model ? "first lateral mode of the model" : "params", "mode_frequency_hz",
		      real_or_null(f1)),
	    &bad);

	const json_t *sw = json_object_get(canon, "sweep");
	if (json_is_object(sw)) {
		const json_t *vals = json_object_get(sw, "values");
		int rot = strcmp(str_or(json_string_value(json_object_get(sw, "parameter"))),
				 "rotation_speed") == 0;
		int n = (int)json_array_size(vals);
		double x[API_MAX_WHIRL_SWEEP];
		for (int i = 0; i < n && i < API_MAX_WHIRL_SWEEP; i++)
			x[i] = json_number_value(json_array_get(vals, i)) * (rot ? TWO_PI : 1.0);
		st = eng_whirl_lumped_sweep(
		    &p, rot ? ENG_WHIRL_SWEEP_ROTATION_SPEED : ENG_WHIRL_SWEEP_FRICTION, x, n, ctl, &sr);
		if (st != ENG_OK) {
			api_error_engine(err, st, k->name);
			goto out;
		}
		put(res, "sweep", lp_sweep_json(&sr), &bad);
	}
	const json_t *cr = json_object_get(canon, "critical_friction");
	if (json_is_object(cr)) {
		double mc = NAN, lo = num(cr, "min"), hi = num(cr, "max"), tol = num(cr, "tolerance");
		st = eng_whirl_critical_friction(&p, lo, hi, tol, ctl, &mc);
		if (st == ENG_EINVAL) {
			api_error_set(err, 422, "invalid_value", "params.critical_friction",
				      "params.critical_friction: the simulation with friction %g (min) "
				      "must not end in backward whirl and with %g (max) must; widen the "
				      "bracket or lengthen params.duration",
				      lo, hi);
			goto out;
		}
		if (st != ENG_OK) {
			api_error_engine(err, st, k->name);
			goto out;
		}
		put(res, "critical_friction",
		    json_pack("{s:f,s:f,s:f,s:f}", "value", mc, "min", lo, "max", hi, "tolerance", tol),
		    &bad);
	}
	put(res, "units",
	    json_pack("{s:s,s:s,s:s}", "whirl_speed_hz",
		      "Hz, signed: negative is backward whirl (eq. 5.38, 5.42)", "whirl_radius_m",
		      "m, distance of the bit centre from the hole centre", "x_m",
		      "m, bit centre in the hole frame"),
	    &bad);
	if (bad)
		goto oom;
	*result = res;
	res = NULL;
	rc = 0;
	goto out;
oom:
	oom_error(err, k);
out:
	json_decref(warnings);
	json_decref(res);
	eng_whirl_lumped_result_free(&r);
	eng_whirl_sweep_result_free(&sr);
	return rc;
}

int api_whirl_lumped_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err)
{
	const json_t *sw = json_object_get(result, "sweep");
	if (json_is_object(sw)) {
		static const char *const cols[] = {"whirl_speed_hz", "whirl_radius_m",
						   "closed_form_whirl_speed_hz",
						   "closed_form_whirl_radius_m"};
		int rot = strcmp(str_or(json_string_value(json_object_get(sw, "parameter"))),
				 "rotation_speed") == 0;
		const char *vk = rot ? "rotation_speed_hz" : "friction";
		const json_t *vals = json_object_get(sw, vk);
		api_buf_printf(b, "%s,regime,steady,contact", vk);
		for (size_t c = 0; c < sizeof cols / sizeof cols[0]; c++)
			api_buf_printf(b, ",%s", cols[c]);
		api_buf_printf(b, "\n");
		for (size_t i = 0; i < json_array_size(vals) && !b->failed; i++) {
			api_buf_printf(
			    b, "%.12g,%s,%d,%d", json_number_value(json_array_get(vals, i)),
			    str_or(json_string_value(json_array_get(json_object_get(sw, "regime"), i))),
			    json_is_true(json_array_get(json_object_get(sw, "steady"), i)),
			    json_is_true(json_array_get(json_object_get(sw, "contact"), i)));
			for (size_t c = 0; c < sizeof cols / sizeof cols[0]; c++)
				api_buf_printf(
				    b, ",%.12g",
				    json_number_value(json_array_get(json_object_get(sw, cols[c]), i)));
			api_buf_printf(b, "\n");
		}
	} else {
		const json_t *s = json_object_get(result, "simulation");
		const json_t *t = json_object_get(s, "time_s"), *x = json_object_get(s, "x_m"),
			     *y = json_object_get(s, "y_m");
		if (!json_is_array(t) || !json_is_array(x) || !json_is_array(y)) {
			api_error_set(err, 422, "invalid_value", "simulation",
				      "the result has no simulation time series");
			return -1;
		}
		api_buf_printf(b, "time_s,x_m,y_m,r_m\n");
		for (size_t i = 0; i < json_array_size(t) && !b->failed; i++) {
			double xi = json_number_value(json_array_get(x, i));
			double yi = json_number_value(json_array_get(y, i));
			api_buf_printf(b, "%.12g,%.12g,%.12g,%.12g\n",
				       json_number_value(json_array_get(t, i)), nz(xi), nz(yi),
				       hypot(xi, yi));
		}
	}
	if (b->failed) {
		api_error_set(err, 500, "engine_error", "", "%s: the table is too large", k->name);
		return -1;
	}
	return 0;
}
