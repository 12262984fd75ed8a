/* api/kind_stickslip.c: kind torsional.stick_slip (issue 17, DESIGN 5.5): the torsional wave
 * equation along its characteristics with Coulomb friction in a surveyed well, a top drive and
 * a bit law (engine/stickslip.h), its static analytics and the linearised stability.
 *
 * What the kind uses of the model: sections (G, density, diameters; the friction radius is
 * the outer radius), mass components' inertia, the bit's inertia and torsional damper, mud
 * (buoyancy), damping (the torsional decay rate of the modal kinds), model.well.survey.
 * Ignored and listed in "ignored": the top's torsional end (the top drive of params replaces
 * it), the axial and lateral ends, stabilizers, shock subs' axial spring-damper, masses'
 * mass, curvature (the survey gives it). Refused (422): a bit fixed or on a torsional spring,
 * a shock sub of finite torsional stiffness (the engine's characteristics carry no spring).
 *
 * Params: the rows below. The bit and the controller are unions: one superset of rows reads
 * every key (units, bounds, unknown keys), then the keys of the chosen law / controller type
 * are required and the others refused, so that the canonical form holds only what is used.
 * Speeds are read as frequencies (Hz in canonical form) and go to the engine in rad/s. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "kinds.h"
#include "params.h"
#include "stickslip.h"
#include "units.h"

#define TWO_PI	  (2.0 * M_PI)
#define RPM_PER_RAD_S (60.0 / TWO_PI)
#define STAB_DEFAULT_MODES 3
#define CRIT_SPEED_FACTOR  10.0 /* the critical speed is searched up to 10 x the setpoint */
/* initial steady: the default relative speed perturbation, 1 %: small enough for the linear
 * growth or decay the stability analysis predicts to show before any nonlinearity (the bit
 * sticks only once the first mode's swing reaches the mean speed), large enough to stand 12
 * decades above rounding */
#define SS_DEFAULT_PERTURBATION 0.01

typedef eng_stickslip_params SP;

static const char *const w_normal[] = {"gravity", "soft_string", NULL};
static const char *const w_ctrl[] = {"pi", "stiff", "soft_torque", NULL};
static const char *const w_mode[] = {"off_bottom", "on_bottom", NULL};
static const char *const w_law[] = {"stribeck", "detournay", NULL};
static const char *const w_initial[] = {"rest", "steady", NULL}; /* eng_ss_initial's order */

#define ND  API_P_NULL_DEFAULT
#define LOO API_P_LO_OPEN

static const api_param friction_rows[] = {
    {"static", API_P_QUANTITY, API_DIM_NONE, API_P_REQUIRED, 0, 10, 0, NULL, NULL, API_P_AT(SP, mu_static),
     "string-wall static friction coefficient (>= 0)"},
    {"dynamic", API_P_QUANTITY, API_DIM_NONE, API_P_REQUIRED, 0, 10, 0, NULL, NULL, API_P_AT(SP, mu_dynamic),
     "string-wall sliding friction coefficient, 0 <= dynamic <= static"},
    API_PARAM_END};

static const api_param controller_rows[] = {
    {"type", API_P_ENUM, API_DIM_NONE, 0, 0, 0, 0, w_ctrl, NULL, API_P_AT(SP, top_drive.type),
     "pi: a PI speed controller (kp, ki); stiff: the speed is imposed; soft_torque: PI gains tuned "
     "to absorb the first torsional mode (Kyllingstad & Nessjoen 2009)"},
    {"kp", API_P_QUANTITY, API_DIM_ROT_DAMPING, ND | API_P_NO_LO, 0, API_MAX_MAGNITUDE, 0, NULL, NULL,
     API_P_AT(SP, top_drive.kp), "pi: proportional gain (> 0: stable on the rigid string)"},
    {"ki", API_P_QUANTITY, API_DIM_ROT_STIFFNESS, ND | API_P_NO_LO, 0, API_MAX_MAGNITUDE, 0, NULL, NULL,
     API_P_AT(SP, top_drive.ki), "pi: integral gain (>= 0)"},
    API_PARAM_END};

static const api_param top_drive_rows[] = {
    {"inertia", API_P_QUANTITY, API_DIM_INERTIA, ND, 0, API_MAX_MAGNITUDE, 0, NULL, NULL,
     API_P_AT(SP, top_drive.inertia), "top drive inertia (pi and soft_torque; not with stiff)"},
    {"rpm", API_P_QUANTITY, API_DIM_FREQUENCY, API_P_REQUIRED | API_P_RPM, 0, SS_MAX_RPM, 0, NULL, NULL,
     API_P_AT(SP, top_drive.speed),
     "speed setpoint: a bare number is rev/min (as every rpm of the api), or a frequency (\"2 Hz\"); "
     "canonical in rev/min"},
    {"controller", API_P_OBJECT, API_DIM_NONE, 0, 0, 0, 0, NULL, controller_rows, API_P_NOWHERE,
     "the speed controller"},
    {"ramp", API_P_QUANTITY, API_DIM_TIME, 0, 0, SS_MAX_DURATION_S, 0, NULL, NULL, API_P_AT(SP, top_drive.ramp),
     "first-order time constant of the setpoint rising from rest (0: a step)"},
    API_PARAM_END};

/* The superset of the bit's keys; bit_keys below says which law uses which. */
static const api_param bit_rows[] = {
    {"mode", API_P_ENUM, API_DIM_NONE, 0, 0, 0, 0, w_mode, NULL, API_P_NOWHERE,
     "off_bottom: a free end; on_bottom: the bit law acts"},
    {"law", API_P_ENUM, API_DIM_NONE, ND, 0, 0, 0, w_law, NULL, API_P_NOWHERE,
     "on_bottom: stribeck (velocity-weakening friction) or detournay (Richard, Germay & Detournay 2007)"},
    {"wob", API_P_QUANTITY, API_DIM_FORCE, ND, 0, API_MAX_MAGNITUDE, 0, NULL, NULL, API_P_AT(SP, bit.wob),
     "on_bottom: weight on bit"},
    {"bit_radius", API_P_QUANTITY, API_DIM_LENGTH, ND | LOO, 0, API_MAX_DIAMETER_M, 0, NULL, NULL,
     API_P_AT(SP, bit.radius), "on_bottom: bit radius"},
    {"mu_static", API_P_QUANTITY, API_DIM_NONE, ND, 0, 10, 0, NULL, NULL, API_P_AT(SP, bit.mu_static),
     "stribeck: bit friction coefficient at rest"},
    {"mu_dynamic", API_P_QUANTITY, API_DIM_NONE, ND, 0, 10, 0, NULL, NULL, API_P_AT(SP, bit.mu_dynamic),
     "stribeck: bit friction coefficient at high speed (<= mu_static)"},
    {"decay_speed", API_P_QUANTITY, API_DIM_FREQUENCY, ND | LOO, 0, SS_MAX_RPM / 60.0, 0, NULL, NULL,
     API_P_AT(SP, bit.decay_speed), "stribeck: speed of the exponential decay (a frequency: \"10 rpm\")"},
    {"epsilon", API_P_QUANTITY, API_DIM_PRESSURE, ND, 0, API_MAX_MODULUS_PA, 0, NULL, NULL,
     API_P_AT(SP, bit.epsilon), "detournay: intrinsic specific energy"},
    {"zeta", API_P_QUANTITY, API_DIM_NONE, ND, 0, 100, 0, NULL, NULL, API_P_AT(SP, bit.zeta),
     "detournay: ratio of the vertical to the horizontal cutting force"},
    {"sigma", API_P_QUANTITY, API_DIM_PRESSURE, ND, 0, API_MAX_MODULUS_PA, 0, NULL, NULL,
     API_P_AT(SP, bit.sigma), "detournay: contact stress of the wear flats"},
    {"contact_length", API_P_QUANTITY, API_DIM_LENGTH, ND, 0, API_MAX_DIAMETER_M, 0, NULL, NULL,
     API_P_AT(SP, bit.contact_length), "detournay: total wear-flat length"},
    {"rop", API_P_QUANTITY, API_DIM_VELOCITY, ND | LOO, 0, 1.0, 0, NULL, NULL, API_P_AT(SP, bit.rop),
     "detournay: imposed rate of penetration (\"20 m/h\"); coupled: the initial axial speed"},
    {"mu", API_P_QUANTITY, API_DIM_NONE, ND, 0, 10, 0, NULL, NULL, API_P_AT(SP, bit.mu),
     "detournay: wear-flat friction coefficient (default 0)"},
    {"gamma", API_P_QUANTITY, API_DIM_NONE, ND | LOO, 0, 100, 1, NULL, NULL, API_P_AT(SP, bit.gamma),
     "detournay: bit geometry number (default 1, a flat bit)"},
    {"blades", API_P_INT, API_DIM_NONE, ND, 1, 64, 1, NULL, NULL, API_P_AT(SP, bit.blades),
     "detournay: number of blades (default 1)"},
    {"coupled", API_P_BOOL, API_DIM_NONE, ND, 0, 0, 0, NULL, NULL, API_P_AT(SP, bit.coupled),
     "detournay: the axial motion of the bit coupled to the cut (default false)"},
    {"axial_mass", API_P_QUANTITY, API_DIM_MASS, ND | LOO, 0, API_MAX_MAGNITUDE, 0, NULL, NULL,
     API_P_AT(SP, bit.axial_mass), "detournay, coupled: the axial mass of the bit"},
    API_PARAM_END};

const api_param api_stickslip_params[] = {
    {"normal_force", API_P_ENUM, API_DIM_NONE, 0, 0, 0, 1, w_normal, NULL, API_P_AT(SP, normal_force),
     "gravity: buoyed weight x sin(inclination); soft_string: Johancsik, with the tension x curvature terms"},
    {"friction", API_P_OBJECT, API_DIM_NONE, API_P_REQUIRED, 0, 0, 0, NULL, friction_rows, API_P_NOWHERE,
     "string-wall Coulomb friction (static, dynamic)"},
    {"top_drive", API_P_OBJECT, API_DIM_NONE, API_P_REQUIRED, 0, 0, 0, NULL, top_drive_rows, API_P_NOWHERE,
     "the top drive: inertia, rpm, controller, ramp"},
    {"bit", API_P_OBJECT, API_DIM_NONE, 0, 0, 0, 0, NULL, bit_rows, API_P_NOWHERE,
     "the bit: off_bottom (free) or on_bottom with a law"},
    {"duration", API_P_QUANTITY, API_DIM_TIME, API_P_REQUIRED | LOO, 0, SS_MAX_DURATION_S, 0, NULL, NULL,
     API_P_AT(SP, duration), "simulated time"},
    {"output_interval", API_P_QUANTITY, API_DIM_TIME, ND | LOO, 0, SS_MAX_DURATION_S, 0, NULL, NULL,
     API_P_AT(SP, output_interval), "time between output samples (null: duration / 4000)"},
    {"tolerance", API_P_NUMBER, API_DIM_NONE, API_P_HI_INVALID, SS_MIN_TOLERANCE, 0.1, 0.005, NULL, NULL,
     API_P_AT(SP, tolerance),
     "error bound of the transport: cell travel time and the rounding of section travel times, "
     "relative to the string's travel time"},
    {"initial", API_P_ENUM, API_DIM_NONE, 0, 0, 0, 0, w_initial, NULL, API_P_AT(SP, initial),
     "rest: start at rest, the setpoint rising with the ramp; steady: start in steady rotation at the "
     "setpoint (string torques, drive integral, bit cut of the steady state; the ramp unused) with every "
     "node not imposed turning (1 + initial_perturbation) times faster, to show the growth or decay of "
     "oscillations the stability analysis predicts (needs a drive that holds the setpoint: stiff, "
     "soft_torque, or pi with ki > 0)"},
    {"initial_perturbation", API_P_NUMBER, API_DIM_NONE, ND, -ENG_SS_MAX_PERTURBATION, ENG_SS_MAX_PERTURBATION,
     SS_DEFAULT_PERTURBATION, NULL, NULL, API_P_AT(SP, perturbation),
     "initial steady: the relative speed perturbation (default 0.01); not with initial rest"},
    {"stability_modes", API_P_INT, API_DIM_NONE, 0, 1, SS_MAX_STABILITY_MODES, STAB_DEFAULT_MODES, NULL, NULL,
     API_P_NOWHERE, "modes of the linearised stability analysis (on bottom, velocity-weakening law)"},
    API_PARAM_END};

const char api_stickslip_example[] =
    "{\"kind\":\"torsional.stick_slip\",\"model\":{"
    "\"material\":{\"shear_modulus\":\"79.3 GPa\",\"density\":\"7850 kg/m3\"},"
    "\"sections\":["
    "{\"name\":\"drill pipe\",\"length\":\"1000 m\",\"outer_diameter\":\"5 in\",\"inner_diameter\":\"4.276 in\"},"
    "{\"name\":\"collars\",\"length\":\"200 m\",\"outer_diameter\":\"6.5 in\",\"inner_diameter\":\"2.8125 in\"}],"
    "\"bit\":{\"inertia\":\"50 kg*m2\"},"
    "\"mud\":{\"density\":\"1200 kg/m3\"},"
    "\"well\":{\"survey\":[{\"md\":\"0 m\",\"inclination\":\"0 deg\"},{\"md\":\"300 m\",\"inclination\":\"0 deg\"},"
    "{\"md\":\"800 m\",\"inclination\":\"40 deg\"},{\"md\":\"1200 m\",\"inclination\":\"40 deg\"}]}},"
    "\"params\":{\"friction\":{\"static\":0.3,\"dynamic\":0.195},"
    "\"top_drive\":{\"inertia\":\"2900 kg*m2\",\"rpm\":\"60 rpm\","
    "\"controller\":{\"type\":\"pi\",\"kp\":\"38000 N*m*s/rad\",\"ki\":\"100000 N*m/rad\"},\"ramp\":\"1 s\"},"
    "\"bit\":{\"mode\":\"off_bottom\"},\"duration\":\"10 s\",\"tolerance\":0.02}}";

/* Which bit keys each law uses (besides mode and law): required, then optional (filled with
 * their defaults in canonical form). Index: 0 off bottom, 1 stribeck, 2 detournay. */
static const char *const bit_req[3][8] = {
    {NULL},
    {"wob", "bit_radius", "mu_static", "mu_dynamic", "decay_speed", NULL},
    {"wob", "bit_radius", "epsilon", "zeta", "sigma", "contact_length", "rop", NULL}};
static const char *const bit_opt[3][6] = {{NULL}, {NULL}, {"mu", "gamma", "blades", "coupled", NULL}};

static int in_list(const char *key, const char *const *l)
{
	for (; *l; l++)
		if (strcmp(*l, key) == 0)
			return 1;
	return 0;
}

/* The engine's bit law from the canonical bit object: 0 off bottom, 1 stribeck, 2 detournay. */
static int bit_law_of(const json_t *bit)
{
	const char *mode = json_string_value(json_object_get(bit, "mode"));
	const char *law = json_string_value(json_object_get(bit, "law"));
	if (!mode || strcmp(mode, "on_bottom") != 0)
		return 0;
	return law && strcmp(law, "detournay") == 0 ? 2 : 1;
}

/* params.bit: the keys of its law required, the others refused; defaults filled. */
static int bit_union(json_t *bit, api_error *err)
{
	const char *mode = json_string_value(json_object_get(bit, "mode"));
	int on = mode && strcmp(mode, "on_bottom") == 0, law, rc = -1;
	char path[96];
	if (on && json_is_null(json_object_get(bit, "law")) && json_object_set_new(bit, "law", json_string("stribeck")))
		goto oom;
	law = bit_law_of(bit);
	for (const api_param *r = bit_rows + 1; r->key; r++) {
		const json_t *v = json_object_get(bit, r->key);
		snprintf(path, sizeof path, "params.bit.%s", r->key);
		if (strcmp(r->key, "law") == 0) {
			if (!on && !json_is_null(v)) {
				api_error_set(err, 422, "invalid_value", path,
					      "%s: an off_bottom bit has no law (set bit.mode to on_bottom)", path);
				goto out;
			}
			continue;
		}
		int req = in_list(r->key, bit_req[law]), opt = in_list(r->key, bit_opt[law]);
		if (req && json_is_null(v)) {
			api_error_set(err, 422, "missing_field", path, "%s is required by %s", path,
				      law ? (law == 1 ? "the stribeck law" : "the detournay law") : "the bit");
			goto out;
		}
		if (!req && !opt && !json_is_null(v)) {
			api_error_set(err, 422, "invalid_value", path, "%s is not a parameter of %s", path,
				      law == 0 ? "an off_bottom bit" : law == 1 ? "the stribeck law" : "the detournay law");
			goto out;
		}
		if (opt && json_is_null(v)) {
			json_t *d = r->type == API_P_BOOL  ? json_boolean(r->def != 0)
				    : r->type == API_P_INT ? json_integer((json_int_t)r->def)
							   : json_real(r->def);
			if (json_object_set_new(bit, r->key, d) != 0)
				goto oom;
		}
	}
	/* coupled: the axial mass is needed; uncoupled it is refused */
	if (law == 2) {
		int coupled = json_is_true(json_object_get(bit, "coupled"));
		int has_m = !json_is_null(json_object_get(bit, "axial_mass"));
		if (coupled != has_m) {
			api_error_set(err, 422, coupled ? "missing_field" : "invalid_value", "params.bit.axial_mass",
				      coupled ? "params.bit.axial_mass is required by the coupled detournay model"
					      : "params.bit.axial_mass is used only with coupled: true");
			goto out;
		}
	}
	rc = 0;
	goto out;
oom:
	api_error_set(err, 500, "out_of_memory", "params.bit", "out of memory reading params.bit");
out:
	return rc;
}

/* params.top_drive: kp, ki only with pi (and required there), inertia not with stiff and
 * required otherwise; a PI drive must be stable on the rigid string. */
static int top_drive_union(json_t *td, api_error *err)
{
	json_t *c = json_object_get(td, "controller");
	const char *type = json_string_value(json_object_get(c, "type"));
	int pi = type && strcmp(type, "pi") == 0, stiff = type && strcmp(type, "stiff") == 0;
	const json_t *kp = json_object_get(c, "kp"), *ki = json_object_get(c, "ki");
	int has_j = !json_is_null(json_object_get(td, "inertia"));
	if (!pi && (!json_is_null(kp) || !json_is_null(ki))) {
		const char *k = json_is_null(kp) ? "ki" : "kp";
		api_error_set(err, 422, "invalid_value", json_is_null(kp) ? "params.top_drive.controller.ki"
									 : "params.top_drive.controller.kp",
			      "params.top_drive.controller.%s is a gain of the pi controller; %s sets its own", k,
			      type ? type : "this controller");
		return -1;
	}
	if (pi && (json_is_null(kp) || json_is_null(ki))) {
		const char *k = json_is_null(kp) ? "kp" : "ki";
		api_error_set(err, 422, "missing_field",
			      json_is_null(kp) ? "params.top_drive.controller.kp" : "params.top_drive.controller.ki",
			      "params.top_drive.controller.%s is required by the pi controller", k);
		return -1;
	}
	/* J s^2 + kp s + ki is Hurwitz iff kp > 0 and ki >= 0 (the rigid string, J > 0) */
	if (pi && (!(json_number_value(kp) > 0) || json_number_value(ki) < 0)) {
		int bad_kp = !(json_number_value(kp) > 0);
		api_error_set(err, 422, "invalid_value",
			      bad_kp ? "params.top_drive.controller.kp" : "params.top_drive.controller.ki",
			      "params.top_drive.controller: a PI controller with %s is unstable on the rigid "
			      "string (J s^2 + kp s + ki is Hurwitz only for kp > 0 and ki >= 0)",
			      bad_kp ? "kp <= 0" : "ki < 0");
		return -1;
	}
	if (stiff && has_j) {
		api_error_set(err, 422, "invalid_value", "params.top_drive.inertia",
			      "params.top_drive.inertia: a stiff top drive imposes the speed, its inertia plays no "
			      "role (remove it)");
		return -1;
	}
	if (!stiff && !has_j) {
		api_error_set(err, 422, "missing_field", "params.top_drive.inertia",
			      "params.top_drive.inertia is required by the %s controller", type ? type : "pi");
		return -1;
	}
	return 0;
}

/* The engine params from canonical params (speeds to rad/s) and the model's survey. */
static void engine_params(const api_kind *k, const api_model *model, const json_t *canon, SP *ep)
{
	const json_t *bit = json_object_get(canon, "bit");
	static const eng_ss_bit_law laws[] = {ENG_SS_BIT_OFF_BOTTOM, ENG_SS_BIT_STRIBECK, ENG_SS_BIT_DETOURNAY};
	memset(ep, 0, sizeof *ep);
	api_params_copy(k->params, canon, ep);
	ep->survey = model && model->survey.n > 0 ? &model->survey : NULL;
	ep->top_drive.speed *= TWO_PI / 60.0; /* rev/min (an API_P_RPM row) */
	ep->bit.decay_speed *= TWO_PI;
	ep->bit.law = laws[bit_law_of(bit)];
	ep->stick_band = 0; /* the exact set-valued stick law */
	ep->scheme = ENG_SS_CHARACTERISTICS;
	ep->settle_fraction = 0;
}

/* params.initial_perturbation: only with initial steady (its default filled there). */
static int initial_union(json_t *canon, api_error *err)
{
	const char *init = json_string_value(json_object_get(canon, "initial"));
	int steady = init && strcmp(init, "steady") == 0, has = !json_is_null(json_object_get(canon, "initial_perturbation"));
	int rc = -1;
	if (!steady && has) {
		api_error_set(err, 422, "invalid_value", "params.initial_perturbation",
			      "params.initial_perturbation perturbs a steady start: it is used only with "
			      "params.initial \"steady\"");
		goto out;
	}
	if (steady && !has &&
	    json_object_set_new(canon, "initial_perturbation", json_real(SS_DEFAULT_PERTURBATION)) != 0) {
		api_error_set(err, 500, "out_of_memory", "params", "out of memory reading params");
		goto out;
	}
	rc = 0;
out:
	return rc;
}

/* An engine field name ("friction.dynamic", "well.survey", "model") as a request path. */
static void engine_path(const char *field, char *path, size_t n)
{
	if (!field)
		snprintf(path, n, "params");
	else if (strncmp(field, "well.", 5) == 0 || strcmp(field, "model") == 0)
		snprintf(path, n, "%s%s", strcmp(field, "model") ? "model." : "", field);
	else
		snprintf(path, n, "params.%s", field);
}

/* The model parts the engine cannot honour: 422 at their paths. */
static int check_model(const api_model *model, api_error *err)
{
	const eng_model *m = &model->m;
	if (m->bit.torsional.fixed || m->bit.torsional.stiffness != 0) {
		api_error_set(err, 422, "invalid_value", "model.bit.torsional",
			      "model.bit.torsional: torsional.stick_slip needs a bit free to turn (a torsional "
			      "damper is allowed, a fixed bit or a spring to ground is not)");
		return -1;
	}
	for (int i = 0; i < m->ncomponents; i++)
		if (m->components[i].type == ENG_COMP_SHOCK_SUB && isfinite(m->components[i].torsional_stiffness)) {
			char path[96];
			snprintf(path, sizeof path, "model.components[%d].torsional_stiffness", i);
			api_error_set(err, 422, "invalid_value", path,
				      "%s: torsional.stick_slip does not model a torsionally soft shock sub "
				      "(leave it rigid)",
				      path);
			return -1;
		}
	return 0;
}

int api_stickslip_normalise(const api_kind *k, const api_model *model, const json_t *params, json_t **canon,
			    api_error *err)
{
	api_path p;
	SP ep;
	const char *field = NULL;
	char path[128];
	int rc = -1;
	api_path_init(&p, "params");
	if (api_params_read(k->params, params, &p, canon, NULL, err) != 0)
		goto out;
	if (bit_union(json_object_get(*canon, "bit"), err) != 0 ||
	    top_drive_union(json_object_get(*canon, "top_drive"), err) != 0 || check_model(model, err) != 0)
		goto fail;
	json_t *fr = json_object_get(*canon, "friction");
	if (json_number_value(json_object_get(fr, "dynamic")) > json_number_value(json_object_get(fr, "static"))) {
		api_error_set(err, 422, "invalid_value", "params.friction.dynamic",
			      "params.friction.dynamic (%.12g) must not exceed params.friction.static (%.12g)",
			      json_number_value(json_object_get(fr, "dynamic")),
			      json_number_value(json_object_get(fr, "static")));
		goto fail;
	}
	const json_t *bit = json_object_get(*canon, "bit");
	if (bit_law_of(bit) == 1 && json_number_value(json_object_get(bit, "mu_dynamic")) >
					json_number_value(json_object_get(bit, "mu_static"))) {
		api_error_set(err, 422, "invalid_value", "params.bit.mu_dynamic",
			      "params.bit.mu_dynamic must not exceed params.bit.mu_static");
		goto fail;
	}
	if (initial_union(*canon, err) != 0)
		goto fail;
	double duration = json_number_value(json_object_get(*canon, "duration"));
	if (json_is_null(json_object_get(*canon, "output_interval")) &&
	    json_object_set_new(*canon, "output_interval",
				api_json_quantity(api_round_sig(duration / SS_DEFAULT_SAMPLES))) != 0) {
		api_error_set(err, 500, "out_of_memory", "params", "out of memory reading params");
		goto fail;
	}
	double oi = json_number_value(json_object_get(*canon, "output_interval"));
	if (duration / oi + 1 > SS_MAX_SAMPLES) {
		api_error_set(err, 422, "limit_exceeded", "params.output_interval",
			      "params.output_interval gives %.0f samples over the duration; at most %d are kept",
			      duration / oi + 1, SS_MAX_SAMPLES);
		goto fail;
	}
	engine_params(k, model, *canon, &ep);
	if (eng_stickslip_check(&model->m, &ep, &field) != ENG_OK) {
		engine_path(field, path, sizeof path);
		if (field && strcmp(field, "initial") == 0)
			api_error_set(err, 422, "invalid_value", path,
				      "%s: a steady start needs a steady rotation at the setpoint: rpm > 0, a drive "
				      "that holds it (stiff, soft_torque with inertia, or pi with ki > 0) and, on a "
				      "coupled detournay bit, a WOB above sigma bit_radius contact_length",
				      path);
		else
			api_error_set(err, 422, "invalid_value", path,
				      "%s is out of its domain for torsional.stick_slip", path);
		goto fail;
	}
	rc = 0;
	goto out;
fail:
	json_decref(*canon);
	*canon = NULL;
out:
	return rc;
}

/* Mirrors the engine's mesh rule (stickslip.c mesh_setup): the fewest cells per travel time,
 * M >= 1/tolerance, whose rounding of the sections' travel times stays within tolerance; past
 * a search cap the bound M = max(1/tol, nsections / (2 tol)) that always meets it. */
static double cells_per_travel(const eng_model *m, double tol, double *tau)
{
	double M0 = ceil(1 / tol), Mmax = fmax(M0, ceil(m->nsections / (2 * tol))) + 1;
	*tau = 0;
	for (int i = 0; i < m->nsections; i++)
		*tau += m->sections[i].length /
			sqrt(m->sections[i].material.shear_modulus / m->sections[i].material.density);
	for (double M = M0; M < Mmax && M < M0 + 4000; M++) {
		double e = 0;
		for (int i = 0; i < m->nsections; i++) {
			double ti = m->sections[i].length /
				    sqrt(m->sections[i].material.shear_modulus / m->sections[i].material.density);
			double n = fmax(1, round(ti * M / *tau));
			e += fabs(ti - n * *tau / M);
		}
		if (e <= tol * *tau)
			return M + m->nsections; /* cells: at least one per section */
	}
	return Mmax + m->nsections;
}

/* Work model (seconds, one core): the simulation is O(cells x steps), cells ~ M and steps =
 * duration / (tau / M); measured on the 2-core build machine (Dec 2026, see the commit) at
 * 6e-8 s per cell and step under the load of 8 helpers building (5e-8 to 7e-8 over a 1200 m
 * string at tolerance 5e-4 and a 2500 m one at 1e-3 and 2e-3), first taken as 1.2e-7 s per
 * cell step (a factor 2 of margin; replaced by the fit below), plus the stability analysis:
 * ~100 speeds of the critical-speed search, each continuing the modes (on three paths) at
 * O(sections) per characteristic-function evaluation; measured under the same load at 0.03 to
 * 0.8 s for one section and 0.9 to 3.2 s for four (3 and 8 modes), about 0.15 s per section x
 * mode at worst, taken as 0.3. */
#define SS_SECONDS_STABILITY_PER_SECTION_MODE 0.3
/* bench/bench_cost.c (issue 19, CPU time of the example string at tolerance 0.02 and 0.005,
 * 10 and 30 s): cells x steps grew 15.5x from 0.02 to 0.005 but the run time only 8 to 10x
 * (the adaptive steps outgrow the CFL count less than M^2), so the work is fitted as
 * SS_COST_PER_WORK x (cells x steps)^SS_COST_EXPONENT: within 1.5x of every case measured,
 * where the linear 1.2e-7 s per cell step was up to 2.1x high. */
#define SS_COST_PER_WORK 1.0e-6
#define SS_COST_EXPONENT 0.78
double api_stickslip_cost(const api_kind *k, const api_model *model, const json_t *canon)
{
	double tau, tol = json_number_value(json_object_get(canon, "tolerance"));
	double M = cells_per_travel(&model->m, tol, &tau);
	double steps = json_number_value(json_object_get(canon, "duration")) * (M - model->m.nsections) / tau;
	int law = bit_law_of(json_object_get(canon, "bit"));
	(void)k;
	int coupled = law == 2 && json_is_true(json_object_get(json_object_get(canon, "bit"), "coupled"));
	double modes = (double)json_integer_value(json_object_get(canon, "stability_modes"));
	return 1e-3 + SS_COST_PER_WORK * pow(M * steps, SS_COST_EXPONENT) +
	       (law && !coupled ? SS_SECONDS_STABILITY_PER_SECTION_MODE * modes *
				      (model->m.nsections + model->m.ncomponents + 1)
				: 0);
}

static const char *regime_word(eng_ss_regime r)
{
	return r == ENG_SS_STICK_SLIP ? "stick_slip" : r == ENG_SS_TORSIONAL_OSCILLATION ? "torsional_oscillation"
											 : "smooth";
}

static json_t *ignored_parts(const eng_model *m, int *oom)
{
	json_t *l = json_array();
	if (!l) {
		*oom = 1;
		return NULL;
	}
	api_ignore_path(l, api_end1_set(&m->top.torsional), "model.top.torsional", -1, oom);
	api_ignore_path(l, api_end1_set(&m->top.axial), "model.top.axial", -1, oom);
	api_ignore_path(l, m->top.lateral.kind != ENG_LAT_FREE, "model.top.lateral", -1, oom);
	api_ignore_path(l, api_end1_set(&m->bit.axial), "model.bit.axial", -1, oom);
	api_ignore_path(l, m->bit.mass != 0, "model.bit.mass", -1, oom);
	api_ignore_path(l, m->bit.lateral.kind != ENG_LAT_FREE, "model.bit.lateral", -1, oom);
	api_ignore_path(l, m->curvature.present, "model.curvature", -1, oom);
	for (int i = 0; i < m->ncomponents; i++) {
		const eng_component *c = &m->components[i];
		api_ignore_path(l, c->type == ENG_COMP_STABILIZER, "", i, oom);
		if (c->type == ENG_COMP_SHOCK_SUB) {
			api_ignore_path(l, 1, ".stiffness", i, oom);
			api_ignore_path(l, c->damping != 0, ".damping", i, oom);
			api_ignore_path(l, c->torsional_damping != 0, ".torsional_damping", i, oom);
		}
		if (c->type == ENG_COMP_MASS)
			api_ignore_path(l, c->mass != 0, ".mass", i, oom);
	}
	return l;
}

/* The stability object (on bottom, velocity-weakening law), or JSON null with *note set. */
static json_t *stability_json(const api_kind *k, const api_model *model, const SP *ep, int nmodes,
			      double bit_speed_mean, const eng_control *ctl, const char **note, int *st)
{
	SP q = *ep;
	eng_ss_stability *s = NULL;
	json_t *o = NULL, *modes = NULL, *over = NULL;
	(void)k;
	*st = ENG_OK;
	*note = NULL;
	/* a PI drive without integral action turns the bit at its operating speed, not at the
	 * setpoint: linearise there (stickslip.h) */
	if (q.top_drive.type == ENG_SS_TD_PI && q.top_drive.ki == 0 && bit_speed_mean > 0)
		q.top_drive.speed = bit_speed_mean;
	int rc = eng_stickslip_stability_alloc(&model->m, &q, nmodes, CRIT_SPEED_FACTOR * q.top_drive.speed, ctl, &s);
	if (rc == ENG_EUNSUPPORTED) {
		*note = "the linearised stability of the coupled axial-torsional detournay model is not available";
		o = json_null();
		goto out;
	}
	if (rc != ENG_OK) {
		*st = rc;
		goto out;
	}
	if (!(modes = json_array()))
		goto out;
	/* the engine lists oscillatory modes only (Im s > 0); the real roots it met apart */
	for (int i = 0; i < s->nmodes; i++) {
		json_t *row = json_pack("{s:i,s:f,s:f}", "mode", i + 1, "frequency_hz", cimag(s->s[i]) / TWO_PI,
					"growth_rate_per_s", creal(s->s[i]));
		if (!row || json_array_append_new(modes, row) != 0)
			goto out;
	}
	if (!(over = json_array()))
		goto out;
	for (int i = 0; i < s->noverdamped; i++)
		if (json_array_append_new(over, json_pack("{s:f}", "growth_rate_per_s", s->overdamped[i])) != 0)
			goto out;
	double crit = s->critical_speed;
	o = json_pack("{s:o,s:o,s:o,s:f,s:f,s:i}", "critical_rpm",
		      isfinite(crit) ? json_real(crit * RPM_PER_RAD_S) : json_null(), "modes", modes, "overdamped",
		      over, "linearised_at_rpm", q.top_drive.speed * RPM_PER_RAD_S, "bit_slope_n_m_s_per_rad",
		      s->bit_slope, "critical_mode", s->critical_mode);
	modes = over = NULL;
	if (o && crit == 0)
		json_object_set_new(o, "note", json_string("no mode grows at any speed up to 10 x the setpoint: "
							   "critical_rpm 0 means none was found"));
	if (o && isinf(crit))
		json_object_set_new(o, "note", json_string("a mode grows at every speed up to 10 x the setpoint: "
							   "the critical speed lies above it (critical_rpm null)"));
out:
	json_decref(modes);
	json_decref(over);
	eng_ss_stability_free(s);
	return o;
}

int api_stickslip_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
		      api_error *err)
{
	const api_model *model = ctx->model;
	eng_stickslip_result *r = NULL;
	json_t *res = NULL, *stab = NULL;
	SP ep;
	int rc = -1, oom = 0, st;
	const char *note = NULL;

	*result = NULL;
	engine_params(k, model, canon, &ep);
	st = eng_stickslip_run_alloc(&model->m, &ep, ctx->ctl, &r);
	if (st != ENG_OK) {
		api_error_engine(err, st, k->name);
		goto out;
	}
	const eng_ss_summary *sm = &r->summary;
	if (ep.bit.law != ENG_SS_BIT_OFF_BOTTOM) {
		int nmodes = (int)json_integer_value(json_object_get(canon, "stability_modes"));
		stab = stability_json(k, model, &ep, nmodes, sm->bit_speed_mean, ctx->ctl, &note, &st);
		if (st != ENG_OK) {
			api_error_engine(err, st, k->name);
			goto out;
		}
		if (!stab)
			goto oom;
	}
	/* decimation of long series: every stride-th sample (the summary uses all of them) */
	size_t n = (size_t)r->nsamples, stride = (n + SS_MAX_JSON_POINTS - 1) / SS_MAX_JSON_POINTS;
	if (stride < 1)
		stride = 1;
	size_t nd = (n + stride - 1) / stride;
	for (size_t i = 0; i < nd; i++) {
		r->time[i] = r->time[i * stride];
		r->surface_speed[i] = r->surface_speed[i * stride];
		r->bit_speed[i] = r->bit_speed[i * stride];
		r->surface_torque[i] = r->surface_torque[i * stride];
		r->bit_torque[i] = r->bit_torque[i * stride];
	}
	res = json_pack("{s:o,s:o,s:o,s:o,s:o}", "time_s", api_json_doubles(r->time, nd, 1.0), "surface_rpm",
			api_json_doubles(r->surface_speed, nd, RPM_PER_RAD_S), "bit_rpm",
			api_json_doubles(r->bit_speed, nd, RPM_PER_RAD_S), "surface_torque_n_m",
			api_json_doubles(r->surface_torque, nd, 1.0), "bit_torque_n_m",
			api_json_doubles(r->bit_torque, nd, 1.0));
	if (!res)
		goto oom;
	json_t *sum = json_pack(
	    "{s:s,s:f,s:f,s:f,s:f,s:f,s:f,s:f,s:f,s:f,s:f}", "regime", regime_word(sm->regime), "stick_slip_severity",
	    sm->severity, "period_s", sm->period, "bit_rpm_max", sm->bit_speed_max * RPM_PER_RAD_S, "bit_rpm_mean",
	    sm->bit_speed_mean * RPM_PER_RAD_S, "surface_torque_min_n_m", sm->surface_torque_min,
	    "surface_torque_max_n_m", sm->surface_torque_max, "stuck_fraction", sm->stuck_fraction,
	    "static_friction_torque_n_m", sm->static_friction_torque, "twist_at_breakover_rad",
	    sm->twist_at_breakover, "rotating_friction_torque_n_m", sm->rotating_friction_torque);
	if (!sum || json_object_update(res, sum) != 0) {
		json_decref(sum);
		goto oom;
	}
	json_decref(sum);
	json_t *num = json_pack("{s:f,s:I,s:f,s:f,s:i,s:i}", "time_step_s", r->dt, "cells", (json_int_t)r->cells,
				"travel_time_error", r->travel_time_error, "first_mode_hz", r->first_mode_hz,
				"samples", r->nsamples, "decimation", (int)stride);
	if (!num || json_object_set_new(res, "numerics", num) != 0)
		goto oom;
	if (ep.top_drive.type == ENG_SS_TD_SOFT_TORQUE &&
	    json_object_set_new(res, "soft_torque", json_pack("{s:f,s:f}", "kp", r->soft_kp, "ki", r->soft_ki)) != 0)
		goto oom;
	if (stab) {
		if (json_object_set_new(res, "stability", stab) != 0) {
			stab = NULL;
			goto oom;
		}
		stab = NULL;
		if (note && json_object_set_new(res, "stability_note", json_string(note)) != 0)
			goto oom;
	}
	json_t *units = json_pack("{s:s,s:s,s:s,s:s,s:s,s:s}", "time_s", "s", "surface_rpm", "rpm", "bit_rpm", "rpm",
				  "surface_torque_n_m", "N*m (the torque in the string at its top)", "bit_torque_n_m",
				  "N*m (the torque the string delivers to the bit)", "stability.growth_rate_per_s",
				  "1/s (positive: the mode grows)");
	if (!units || json_object_set_new(res, "units", units) != 0)
		goto oom;
	json_t *ign = ignored_parts(&model->m, &oom);
	if (!ign || oom || json_object_set_new(res, "ignored", ign) != 0)
		goto oom;
	*result = res;
	res = NULL;
	rc = 0;
	goto out;
oom:
	api_error_set(err, 500, "engine_error", "", "%s: out of memory building the result", k->name);
out:
	json_decref(stab);
	json_decref(res);
	eng_stickslip_result_free(r);
	return rc;
}

int api_stickslip_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err)
{
	static const char *const cols[] = {"time_s", "surface_rpm", "bit_rpm", "surface_torque_n_m", "bit_torque_n_m"};
	const json_t *a[5];
	size_t n = 0;
	for (int c = 0; c < 5; c++) {
		a[c] = json_object_get(result, cols[c]);
		if (!json_is_array(a[c]) || (c && json_array_size(a[c]) != n)) {
			api_error_set(err, 422, "invalid_value", cols[c], "the result has no %s series", cols[c]);
			return -1;
		}
		n = json_array_size(a[c]);
	}
	api_buf_printf(b, "time_s,surface_rpm,bit_rpm,surface_torque_n_m,bit_torque_n_m\n");
	for (size_t i = 0; i < n && !b->failed; i++)
		for (int c = 0; c < 5; c++)
			api_buf_printf(b, "%.12g%s", json_number_value(json_array_get(a[c], i)), c < 4 ? "," : "\n");
	if (b->failed) {
		api_error_set(err, 500, "engine_error", "", "%s: the table is too large", k->name);
		return -1;
	}
	return 0;
}
