/* api/kind_whirl_fem.c: kind whirl.fem (thesis ch. 6): the BHA of the model as 3D Timoshenko
 * beam elements with the disk-holewall contact element at the bit (or params.contact.at),
 * integrated by HHT-alpha from rest to its steady whirl (engine/fem3d.h).
 *
 * Canonical params (SI; frequencies in Hz as everywhere in the api, converted to rad/s for
 * the engine): every default filled, so that the stored request says what was computed. The
 * model gives sections, materials, stabilizers (supports), masses, mud and boundaries; curved
 * strings, shock subs and Squire-Whitehouse damping are refused. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fem3d.h"
#include "kinds.h"
#include "params.h"
#include "units.h"

/* The caps of this kind are in api/limits.h. */

static const double TWO_PI = 2.0 * M_PI;

/* ==== schema and example ============================================================ */

#define Q "[\"number\",\"string\"]"
const char api_whirl_fem_schema[] =
    "{\"$schema\":\"https://json-schema.org/draft/2020-12/schema\",\"type\":\"object\","
    "\"additionalProperties\":false,\"required\":[\"rotation_speed\",\"contact\",\"duration\"],"
    "\"properties\":{"
    "\"rotation_speed\":{\"type\":" Q ",\"description\":\"constant rotation speed omega of "
    "the BHA, > 0, at most 50 Hz\"},"
    "\"contact\":{\"type\":\"object\",\"additionalProperties\":false,\"required\":[\"clearance\","
    "\"wall_stiffness\",\"friction\",\"disk_radius\"],\"properties\":{"
    "\"at\":{\"type\":" Q ",\"default\":\"bit\",\"description\":\"position of the contact disk "
    "from the top of the string, or \\\"bit\\\"\"},"
    "\"clearance\":{\"type\":" Q ",\"description\":\"Delta R = R_h - R_d (eq. 6.10), > 0\"},"
    "\"wall_stiffness\":{\"type\":" Q ",\"description\":\"k_e of eq. 6.12 (N/m for the linear "
    "law)\"},"
    "\"wall_damping\":{\"type\":" Q ",\"default\":0,\"description\":\"c of eq. 6.15 (N*s/m)\"},"
    "\"exponent\":{\"type\":\"number\",\"exclusiveMinimum\":0,\"maximum\":4,\"default\":1,"
    "\"description\":\"m of eq. 6.13: 1 linear, 1.5 hard, 2/3 soft; k_e is then in N/m^m\"},"
    "\"friction\":{\"type\":\"number\",\"minimum\":0,\"maximum\":2,\"description\":\"mu_t, "
    "transverse (eq. 6.18)\"},"
    "\"axial_friction\":{\"type\":\"number\",\"minimum\":0,\"maximum\":2,\"default\":0,"
    "\"description\":\"mu_l, longitudinal (eq. 6.25)\"},"
    "\"disk_radius\":{\"type\":" Q ",\"description\":\"R_d (the bit radius at the bit)\"},"
    "\"slip_velocity\":{\"type\":" Q ",\"default\":0.001,\"description\":\"epsilon of eq. "
    "6.23 and 6.29 (m/s)\"}}},"
    "\"side_force\":{\"type\":\"object\",\"additionalProperties\":false,\"properties\":{"
    "\"amplitude\":{\"type\":" Q ",\"default\":0,\"description\":\"F_0 of eq. 6.53, at the "
    "contact point\"},"
    "\"frequency\":{\"type\":" Q ",\"description\":\"omega_ext of eq. 6.53, signed (> 0 turns "
    "with the rotation); default the rotation speed\"}}},"
    "\"structural_damping\":{\"type\":\"object\",\"additionalProperties\":false,\"properties\":{"
    "\"mass\":{\"type\":\"number\",\"minimum\":0,\"default\":0,\"description\":\"Rayleigh a of "
    "C = a M + b K, 1/s\"},"
    "\"stiffness\":{\"type\":\"number\",\"minimum\":0,\"default\":0.0003,\"description\":"
    "\"Rayleigh b, s\"}}},"
    "\"mesh\":{\"type\":\"object\",\"additionalProperties\":false,\"properties\":{"
    "\"max_element_length\":{\"type\":" Q ",\"default\":0.5,\"description\":\"largest beam "
    "element (mesh density)\"}}},"
    "\"duration\":{\"type\":" Q ",\"description\":\"simulated time from rest (s); zero initial "
    "conditions, no gravity\"},"
    "\"hht_alpha\":{\"type\":\"number\",\"minimum\":0,\"maximum\":0.3333333333333333,"
    "\"default\":0.1,\"description\":\"numerical damping of eq. 6.5: spectral radius at "
    "infinity (1 - alpha)/(1 + alpha)\"},"
    "\"tolerance\":{\"type\":\"number\",\"minimum\":1e-8,\"maximum\":0.05,\"default\":0.001,"
    "\"description\":\"relative local error per time step\"},"
    "\"settle_fraction\":{\"type\":\"number\",\"minimum\":0.05,\"maximum\":0.9,\"default\":0.25,"
    "\"description\":\"last part of the run analysed for the steady state\"},"
    "\"output_points\":{\"type\":\"integer\",\"minimum\":2,\"maximum\":200001,\"default\":2001,"
    "\"description\":\"stored samples of the time series\"}}}";

const char api_whirl_fem_example[] =
    "{\"kind\":\"whirl.fem\",\"model\":{\"material\":{\"youngs_modulus\":\"210 GPa\","
    "\"shear_modulus\":\"81 GPa\",\"density\":\"7800 kg/m3\",\"poisson_ratio\":0.3,"
    "\"shear_coefficient\":0.5},\"sections\":[{\"name\":\"collars\",\"length\":\"9 m\","
    "\"outer_diameter\":\"8 in\",\"inner_diameter\":\"2.8125 in\"}],\"components\":[{\"type\":"
    "\"stabilizer\",\"at\":\"6 m\",\"stiffness\":\"rigid\"}],\"top\":{\"lateral\":{\"boundary\":"
    "\"clamped\"}},\"bit\":{\"lateral\":\"free\"}},\"params\":{\"rotation_speed\":\"3 Hz\","
    "\"contact\":{\"clearance\":\"1 mm\",\"wall_stiffness\":\"5e7 N/m\",\"friction\":0.6,"
    "\"disk_radius\":\"100 mm\"},\"side_force\":{\"amplitude\":\"3000 N\",\"frequency\":\"3 Hz\"},"
    "\"duration\":\"4 s\"}}";
#undef Q

/* ==== readers ======================================================================= */


/* An optional sub-object of params: NULL when absent or null, else checked for its keys. */
static int get_obj(const json_t *params, const char *key, const char *const *keys, int required, api_path *p,
		   const json_t **out, api_error *err)
{
	const json_t *v = json_object_get(params, key);
	*out = NULL;
	size_t old = api_path_key(p, key);
	int rc = 0;
	if (!v || json_is_null(v)) {
		if (required) {
			api_error_set(err, 422, "missing_field", p->s, "%s is required", p->s);
			rc = -1;
		}
	} else if (api_check_object(v, keys, p, err) != 0) {
		rc = -1;
	} else {
		*out = v;
	}
	api_path_pop(p, old);
	return rc;
}

static double num(const json_t *o, const char *key)
{
	return json_number_value(json_object_get(o, key));
}

/* Engine parameters from canonical params (model borrowed). */
static void wf_params(const json_t *c, const api_model *model, eng_whirl_fem_params *p)
{
	const json_t *ct = json_object_get(c, "contact"), *sf = json_object_get(c, "side_force");
	const json_t *sd = json_object_get(c, "structural_damping"), *me = json_object_get(c, "mesh");
	const json_t *at = json_object_get(ct, "at");
	memset(p, 0, sizeof *p);
	p->model = model ? &model->m : NULL;
	p->max_element_length = num(me, "max_element_length");
	p->rotation_speed = TWO_PI * num(c, "rotation_speed");
	p->contact_at = json_is_number(at) ? json_number_value(at) : NAN;
	p->clearance = num(ct, "clearance");
	p->wall_stiffness = num(ct, "wall_stiffness");
	p->wall_damping = num(ct, "wall_damping");
	p->exponent = num(ct, "exponent");
	p->friction = num(ct, "friction");
	p->axial_friction = num(ct, "axial_friction");
	p->disk_radius = num(ct, "disk_radius");
	p->slip_velocity = num(ct, "slip_velocity");
	p->side_force_amplitude = num(sf, "amplitude");
	p->side_force_frequency = TWO_PI * num(sf, "frequency");
	p->rayleigh_mass = num(sd, "mass");
	p->rayleigh_stiffness = num(sd, "stiffness");
	p->duration = num(c, "duration");
	p->hht_alpha = num(c, "hht_alpha");
	p->tolerance = num(c, "tolerance");
	p->settle_fraction = num(c, "settle_fraction");
	p->output_points = (int)json_integer_value(json_object_get(c, "output_points"));
}

/* Nodes of the mesh the engine will build (upper bound): elements per span plus breakpoints. */
static double wf_nodes(const api_model *model, double hmax)
{
	double L = eng_model_length(&model->m);
	return ceil(L / hmax) + model->m.nsections + model->m.ncomponents + 3;
}

int api_whirl_fem_normalise(const api_kind *k, const api_model *model, const json_t *params, json_t **canon,
			    api_error *err)
{
	static const char *const keys[] = {
	    "rotation_speed", "contact",   "side_force",      "structural_damping", "mesh", "duration",
	    "hht_alpha",      "tolerance", "settle_fraction", "output_points",	    NULL};
	static const char *const ckeys[] = {
	    "at",	"clearance",	  "wall_stiffness", "wall_damping",  "exponent",
	    "friction", "axial_friction", "disk_radius",    "slip_velocity", NULL};
	static const char *const skeys[] = {"amplitude", "frequency", NULL};
	static const char *const dkeys[] = {"mass", "stiffness", NULL};
	static const char *const mkeys[] = {"max_element_length", NULL};
	api_path p;
	json_t *c = NULL;
	const json_t *ct, *sf, *sd, *me;
	int rc = -1, points;
	*canon = NULL;
	api_path_init(&p, "params");
	if (!model) {
		api_error_set(err, 422, "missing_field", "model", "%s needs a drillstring model (the BHA)",
			      k->name);
		return -1;
	}
	if (!params) {
		api_error_set(err, 422, "missing_field", "params",
			      "params are required (rotation_speed, contact, duration)");
		return -1;
	}
	if (api_check_object(params, keys, &p, err) != 0)
		return -1;
	double L = eng_model_length(&model->m);
	double w, dur, alpha, tol, settle;
	if (api_get_quantity(params, "rotation_speed", API_DIM_FREQUENCY, API_P_NULL_ABSENT | API_P_REQUIRED | API_P_LO_OPEN, 0, API_MAX_WHIRL_FEM_ROTATION_HZ, 0, &p, &w, NULL, err) != 0 ||
	    api_get_quantity(params, "duration", API_DIM_TIME, API_P_NULL_ABSENT | API_P_REQUIRED | API_P_LO_OPEN, 0, API_MAX_WHIRL_FEM_DURATION_S, 0, &p, &dur, NULL, err) != 0 ||
	    api_get_quantity(params, "hht_alpha", API_DIM_NONE, API_P_NULL_ABSENT, 0, 1.0 / 3.0, 0.1, &p, &alpha, NULL, err) != 0 ||
	    api_get_quantity(params, "tolerance", API_DIM_NONE, API_P_NULL_ABSENT, 1e-8, 0.05, 1e-3, &p, &tol, NULL, err) != 0 ||
	    api_get_quantity(params, "settle_fraction", API_DIM_NONE, API_P_NULL_ABSENT, 0.05, 0.9, 0.25, &p, &settle, NULL, err) !=
		0 ||
	    api_get_int(params, "output_points", API_DEFAULT_WHIRL_FEM_SAMPLES, 2, ENG_WHIRL_MAX_SAMPLES, &p,
			&points, err) != 0)
		return -1;
	/* contact */
	double at = NAN, cl, ke, cw, ex, mu, mul, rd, eps;
	if (get_obj(params, "contact", ckeys, 1, &p, &ct, err) != 0)
		return -1;
	size_t old = api_path_key(&p, "contact");
	const json_t *atv = json_object_get(ct, "at");
	int bad = 0;
	if (atv && !json_is_null(atv) &&
	    !(json_is_string(atv) && strcmp(json_string_value(atv), "bit") == 0)) {
		bad = api_get_quantity(ct, "at", API_DIM_LENGTH, API_P_NULL_ABSENT | API_P_REQUIRED, 0, INFINITY, 0, &p, &at, NULL, err);
		if (!bad && at > L) {
			/* not a cap: a point below the bit is not on the string */
			api_path_key(&p, "at");
			api_error_set(err, 422, "invalid_value", p.s,
				      "%s (%g m) lies below the bit: the string is %g m long (use \"bit\" "
				      "or a distance from the top up to %g m)",
				      p.s, at, L, L);
			bad = 1;
		}
	}
	/* k_e is in N/m^m: a stiffness (any unit of N/m) for the linear law, else a number in SI */
	bad = bad ||
	      api_get_quantity(ct, "clearance", API_DIM_LENGTH, API_P_NULL_ABSENT | API_P_REQUIRED | API_P_LO_OPEN, 0, API_MAX_DIAMETER_M, 0, &p, &cl, NULL, err) ||
	      api_get_quantity(ct, "exponent", API_DIM_NONE, API_P_NULL_ABSENT | API_P_LO_OPEN, 0, 4.0, 1, &p, &ex, NULL, err) ||
	      api_get_quantity(ct, "wall_stiffness", ex == 1.0 ? API_DIM_STIFFNESS : API_DIM_NONE, API_P_NULL_ABSENT | API_P_REQUIRED | API_P_LO_OPEN, 0, API_MAX_MAGNITUDE, 0, &p, &ke, NULL, err) ||
	      api_get_quantity(ct, "wall_damping", API_DIM_DAMPING, API_P_NULL_ABSENT, 0, API_MAX_MAGNITUDE, 0, &p, &cw, NULL, err) ||
	      api_get_quantity(ct, "friction", API_DIM_NONE, API_P_NULL_ABSENT | API_P_REQUIRED, 0, 2.0, 0, &p, &mu, NULL, err) ||
	      api_get_quantity(ct, "axial_friction", API_DIM_NONE, API_P_NULL_ABSENT, 0, 2.0, 0, &p, &mul, NULL, err) ||
	      api_get_quantity(ct, "disk_radius", API_DIM_LENGTH, API_P_NULL_ABSENT | API_P_REQUIRED | API_P_LO_OPEN, 0, API_MAX_DIAMETER_M / 2, 0, &p, &rd, NULL, err) ||
	      api_get_quantity(ct, "slip_velocity", API_DIM_VELOCITY, API_P_NULL_ABSENT | API_P_LO_OPEN, 0, 10.0, 1e-3, &p, &eps, NULL, err);
	api_path_pop(&p, old);
	if (bad)
		return -1;
	/* side force, damping, mesh */
	double F0 = 0, wext = w, ra = 0, rb = 3e-4, hmax = 0.5;
	if (get_obj(params, "side_force", skeys, 0, &p, &sf, err) != 0 ||
	    get_obj(params, "structural_damping", dkeys, 0, &p, &sd, err) != 0 ||
	    get_obj(params, "mesh", mkeys, 0, &p, &me, err) != 0)
		return -1;
	if (sf) {
		old = api_path_key(&p, "side_force");
		bad = api_get_quantity(sf, "amplitude", API_DIM_FORCE, API_P_NULL_ABSENT, 0, API_MAX_MAGNITUDE, 0, &p, &F0, NULL, err) ||
		      api_get_quantity(sf, "frequency", API_DIM_FREQUENCY, API_P_NULL_ABSENT, -API_MAX_WHIRL_FEM_ROTATION_HZ, API_MAX_WHIRL_FEM_ROTATION_HZ, w, &p, &wext, NULL, err);
		api_path_pop(&p, old);
		if (bad)
			return -1;
	}
	if (sd) {
		old = api_path_key(&p, "structural_damping");
		bad = api_get_quantity(sd, "mass", API_DIM_NONE, API_P_NULL_ABSENT, 0, 1e4, 0, &p, &ra, NULL, err) ||
		      api_get_quantity(sd, "stiffness", API_DIM_NONE, API_P_NULL_ABSENT, 0, 1.0, 3e-4, &p, &rb, NULL, err);
		api_path_pop(&p, old);
		if (bad)
			return -1;
	}
	if (me) {
		old = api_path_key(&p, "mesh");
		bad = api_get_quantity(me, "max_element_length", API_DIM_LENGTH, API_P_NULL_ABSENT, API_MIN_WHIRL_FEM_ELEMENT_M, API_MAX_STRING_LENGTH_M, 0.5, &p, &hmax, NULL, err);
		api_path_pop(&p, old);
		if (bad)
			return -1;
	}
	if (wf_nodes(model, hmax) > ENG_FEM3D_MAX_NODES) {
		api_error_set(err, 422, "limit_exceeded", "params.mesh.max_element_length",
			      "params.mesh.max_element_length: %g m elements on a %g m string need more "
			      "than %d nodes; use longer elements or model only the BHA",
			      hmax, L, ENG_FEM3D_MAX_NODES);
		return -1;
	}
	c = json_pack("{s:f,s:{s:o,s:f,s:f,s:f,s:f,s:f,s:f,s:f,s:f},s:{s:f,s:f},s:{s:f,s:f},"
		      "s:{s:f},s:f,s:f,s:f,s:f,s:i}",
		      "rotation_speed", w, "contact", "at", isnan(at) ? json_string("bit") : json_real(at),
		      "clearance", cl, "wall_stiffness", ke, "wall_damping", cw, "exponent", ex, "friction",
		      mu, "axial_friction", mul, "disk_radius", rd, "slip_velocity", eps, "side_force",
		      "amplitude", F0, "frequency", wext, "structural_damping", "mass", ra, "stiffness", rb,
		      "mesh", "max_element_length", hmax, "duration", dur, "hht_alpha", alpha, "tolerance",
		      tol, "settle_fraction", settle, "output_points", points);
	if (!c) {
		api_error_set(err, 500, "out_of_memory", "params", "out of memory reading params");
		goto out;
	}
	/* the engine's own checks, and what the beam model cannot honour, before queueing */
	eng_whirl_fem_params ep;
	wf_params(c, model, &ep);
	double hstep, nsteps;
	int st = eng_whirl_fem_min_steps(&ep, &hstep, &nsteps);
	if (st == ENG_OK && nsteps > (double)ENG_WHIRL_FEM_MAX_STEPS) {
		/* the step follows the fastest motion: the first bending mode in contact with a
		 * stiff wall can be far faster than the rotation */
		api_error_set(err, 422, "too_costly", "params.duration",
			      "params.duration: %g s at a largest time step of %.3g s (1/%d of the "
			      "period of the fastest motion, %.4g Hz, among the rotation, the side force "
			      "and the first bending mode in contact) needs at least %.3g steps, more than "
			      "the limit of %ld; shorten the duration or soften params.contact.wall_stiffness",
			      dur, hstep, ENG_WHIRL_FEM_STEPS_PER_PERIOD,
			      1.0 / (ENG_WHIRL_FEM_STEPS_PER_PERIOD * hstep), nsteps, (long)ENG_WHIRL_FEM_MAX_STEPS);
		goto out;
	}
	if (st == ENG_EUNSUPPORTED) {
		api_error_set(err, 422, "invalid_value", "model",
			      "%s: the beam model is straight and has no shock subs or "
			      "Squire-Whitehouse damping; remove model.curvature, shock_sub components "
			      "or use viscous damping",
			      k->name);
		goto out;
	}
	if (st != ENG_OK) {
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

/* Work: HHT steps per simulated second times the cost of a step. Measured (Dec 2026, 2-core
 * build machine, the test BHA of tests/engine/test_fem3d.c: 19 nodes, backward whirl at
 * 50 Hz): ~12000 steps per second, ~1 us per dof and step (3-4 Newton iterations of a
 * banded LU). Steps follow the fastest motion; the estimate takes 250 per period of the
 * faster of 50 Hz and the rotation, and 1.5 us per dof-step. */
double api_whirl_fem_cost(const api_kind *k, const api_model *model, const json_t *canon)
{
	(void)k;
	if (!model)
		return 1e-3;
	double hmax = num(json_object_get(canon, "mesh"), "max_element_length");
	double w = num(canon, "rotation_speed"), dur = num(canon, "duration");
	double ndof = 6.0 * wf_nodes(model, hmax > 0 ? hmax : 0.5);
	double steps = dur * 250.0 * fmax(50.0, fabs(w));
	return 0.01 + steps * ndof * 1.5e-6;
}

/* A JSON array of n doubles times scale. */
static void put(json_t *o, const char *key, json_t *v, int *bad)
{
	if (!v || json_object_set_new(o, key, v) != 0)
		*bad = 1;
}

int api_whirl_fem_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
		api_error *err)
{
	const api_model *model = ctx->model;
	const eng_control *ctl = ctx->ctl;
	eng_whirl_fem_params p;
	eng_whirl_fem_result r;
	json_t *res = NULL, *sim = NULL;
	int rc = -1, bad = 0, st;
	*result = NULL;
	memset(&r, 0, sizeof r);
	if (!model) {
		api_error_set(err, 422, "missing_field", "model", "%s needs a model", k->name);
		return -1;
	}
	wf_params(canon, model, &p);
	if ((st = eng_whirl_fem_run(&p, ctl, &r)) != ENG_OK) {
		api_error_engine(err, st, k->name);
		goto out;
	}
	const eng_whirl_simulation *s = &r.simulation;
	if (!(res = json_object()) || !(sim = json_object()))
		goto oom;
	put(sim, "regime", json_string(eng_whirl_regime_name(s->regime)), &bad);
	put(sim, "whirl_speed_hz", json_real(s->whirl_speed / TWO_PI), &bad);
	put(sim, "whirl_radius_m", json_real(s->whirl_radius), &bad);
	put(sim, "steady", json_boolean(s->steady), &bad);
	put(sim, "contact", json_boolean(s->contact), &bad);
	put(sim, "contact_fraction", json_real(s->contact_fraction), &bad);
	put(sim, "radius_min_m", json_real(s->radius_min), &bad);
	put(sim, "radius_max_m", json_real(s->radius_max), &bad);
	put(sim, "window_start_s", json_real(s->window_start), &bad);
	put(sim, "steps", json_integer(r.hht.naccept), &bad);
	put(sim, "rejected_steps", json_integer(r.hht.nreject), &bad);
	put(sim, "newton_iterations", json_integer(r.hht.nnewton), &bad);
	put(sim, "time_s", api_json_doubles(s->time, s->nsamples, 1.0), &bad);
	put(sim, "x_m", api_json_doubles(s->x, s->nsamples, 1.0), &bad);
	put(sim, "y_m", api_json_doubles(s->y, s->nsamples, 1.0), &bad);
	put(sim, "contact_force_n", api_json_doubles(r.normal_force, s->nsamples, 1.0), &bad);
	put(sim, "friction_force_n", api_json_doubles(r.friction_force, s->nsamples, 1.0), &bad);
	put(sim, "contact_force_x_n", api_json_doubles(r.force_x, s->nsamples, 1.0), &bad);
	put(sim, "contact_force_y_n", api_json_doubles(r.force_y, s->nsamples, 1.0), &bad);
	put(res, "simulation", sim, &bad);
	sim = NULL;
	put(res, "fem",
	    json_pack("{s:i,s:i,s:f,s:f,s:f}", "nodes", r.nnodes, "dofs", 6 * r.nnodes, "contact_at_m",
		      r.contact_z, "first_bending_frequency_hz", r.bending_hz_free,
		      "first_bending_frequency_in_contact_hz", r.bending_hz_contact),
	    &bad);
	put(res, "units",
	    json_pack("{s:s,s:s,s:s,s:s}", "whirl_speed_hz",
		      "Hz, signed: negative is backward whirl (eq. 5.42 over the window)", "whirl_radius_m",
		      "m, distance of the contact node from the hole axis", "x_m",
		      "m, contact node in the hole frame", "contact_force_n",
		      "N, the wall's normal force (eq. 6.12-6.17)"),
	    &bad);
	if (bad)
		goto oom;
	*result = res;
	res = NULL;
	rc = 0;
	goto out;
oom:
	api_error_set(err, 500, "engine_error", "", "%s: out of memory building the result", k->name);
out:
	json_decref(sim);
	json_decref(res);
	eng_whirl_fem_result_free(&r);
	return rc;
}

int api_whirl_fem_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err)
{
	const json_t *s = json_object_get(result, "simulation");
	static const char *const cols[] = {
	    "time_s",		"x_m", "y_m", "contact_force_n", "friction_force_n", "contact_force_x_n",
	    "contact_force_y_n"};
	enum { NC = sizeof cols / sizeof cols[0] };
	const json_t *a[NC];
	for (int c = 0; c < NC; c++) {
		a[c] = json_object_get(s, cols[c]);
		if (!json_is_array(a[c]) || json_array_size(a[c]) != json_array_size(a[0])) {
			api_error_set(err, 422, "invalid_value", "simulation",
				      "the result has no simulation time series");
			return -1;
		}
	}
	api_buf_printf(b, "time_s,x_m,y_m,r_m,contact_force_n,friction_force_n,contact_force_x_n,"
			  "contact_force_y_n\n");
	for (size_t i = 0; i < json_array_size(a[0]) && !b->failed; i++) {
		double v[NC];
		for (int c = 0; c < NC; c++) {
			v[c] = json_number_value(json_array_get(a[c], i));
			if (v[c] == 0.0)
				v[c] = 0.0; /* no "-0" in a table */
		}
		api_buf_printf(b, "%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g\n", v[0], v[1], v[2],
			       hypot(v[1], v[2]), v[3], v[4], v[5], v[6]);
	}
	if (b->failed) {
		api_error_set(err, 500, "engine_error", "", "%s: the table is too large", k->name);
		return -1;
	}
	return 0;
}
