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

#include "kinds.h"
#include "params.h"
#include "units.h"
#include "whirl_fem.h"

/* The caps of this kind are in api/limits.h. */

static const double TWO_PI = 2.0 * M_PI;

/* ==== schema and example ============================================================ */

static const api_param wf_contact[] = {
    {"at", API_P_QUANTITY, API_DIM_LENGTH, API_P_NULL_ABSENT | API_P_BIT, 0, INFINITY, 0, NULL, NULL,
     API_P_NOWHERE, "position of the contact disk from the top of the string, or \"bit\""},
    {"clearance", API_P_QUANTITY, API_DIM_LENGTH, API_P_NULL_ABSENT | API_P_REQUIRED | API_P_LO_OPEN, 0,
     API_MAX_DIAMETER_M, 0, NULL, NULL, API_P_NOWHERE, "Delta R = R_h - R_d (eq. 6.10)"},
    {"exponent", API_P_QUANTITY, API_DIM_NONE, API_P_NULL_ABSENT | API_P_LO_OPEN, 0, 4.0, 1, NULL, NULL,
     API_P_NOWHERE, "m of eq. 6.13: 1 linear, 1.5 hard, 2/3 soft; k_e is then in N/m^m"},
    /* a stiffness for the linear law; with another exponent a number in SI (see normalise) */
    {"wall_stiffness", API_P_QUANTITY, API_DIM_STIFFNESS, API_P_NULL_ABSENT | API_P_REQUIRED | API_P_LO_OPEN,
     0, API_MAX_MAGNITUDE, 0, NULL, NULL, API_P_NOWHERE,
     "k_e of eq. 6.12 (N/m for the linear law; a number in N/m^m for another exponent)"},
    {"wall_damping", API_P_QUANTITY, API_DIM_DAMPING, API_P_NULL_ABSENT, 0, API_MAX_MAGNITUDE, 0, NULL, NULL,
     API_P_NOWHERE, "c of eq. 6.15"},
    {"friction", API_P_QUANTITY, API_DIM_NONE, API_P_NULL_ABSENT | API_P_REQUIRED, 0, 2.0, 0, NULL, NULL,
     API_P_NOWHERE, "mu_t, transverse (eq. 6.18)"},
    {"axial_friction", API_P_QUANTITY, API_DIM_NONE, API_P_NULL_ABSENT, 0, 2.0, 0, NULL, NULL, API_P_NOWHERE,
     "mu_l, longitudinal (eq. 6.25)"},
    {"disk_radius", API_P_QUANTITY, API_DIM_LENGTH, API_P_NULL_ABSENT | API_P_REQUIRED | API_P_LO_OPEN, 0,
     API_MAX_DIAMETER_M / 2, 0, NULL, NULL, API_P_NOWHERE, "R_d (the bit radius at the bit)"},
    {"slip_velocity", API_P_QUANTITY, API_DIM_VELOCITY, API_P_NULL_ABSENT | API_P_LO_OPEN, 0, 10.0, 1e-3,
     NULL, NULL, API_P_NOWHERE, "epsilon of eq. 6.23 and 6.29"},
    API_PARAM_END};

static const api_param wf_side_force[] = {
    {"amplitude", API_P_QUANTITY, API_DIM_FORCE, API_P_NULL_ABSENT, 0, API_MAX_MAGNITUDE, 0, NULL, NULL,
     API_P_NOWHERE, "F_0 of eq. 6.53, at the contact point"},
    {"frequency", API_P_QUANTITY, API_DIM_FREQUENCY, API_P_NULL_DEFAULT, -API_MAX_WHIRL_FEM_ROTATION_HZ,
     API_MAX_WHIRL_FEM_ROTATION_HZ, 0, NULL, NULL, API_P_NOWHERE,
     "omega_ext of eq. 6.53, signed (> 0 turns with the rotation); default the rotation speed"},
    API_PARAM_END};

static const api_param wf_damping[] = {{"mass", API_P_QUANTITY, API_DIM_NONE, API_P_NULL_ABSENT, 0, 1e4, 0,
					NULL, NULL, API_P_NOWHERE, "Rayleigh a of C = a M + b K, 1/s"},
				       {"stiffness", API_P_QUANTITY, API_DIM_NONE, API_P_NULL_ABSENT, 0, 1.0,
					3e-4, NULL, NULL, API_P_NOWHERE, "Rayleigh b, s"},
				       API_PARAM_END};

static const api_param wf_mesh[] = {{"max_element_length", API_P_QUANTITY, API_DIM_LENGTH, API_P_NULL_ABSENT,
				     API_MIN_WHIRL_FEM_ELEMENT_M, API_MAX_STRING_LENGTH_M, 0.5, NULL, NULL,
				     API_P_NOWHERE, "largest beam element (mesh density)"},
				    API_PARAM_END};

const api_param api_whirl_fem_params[] = {
    {"rotation_speed", API_P_QUANTITY, API_DIM_FREQUENCY, API_P_NULL_ABSENT | API_P_REQUIRED | API_P_LO_OPEN,
     0, API_MAX_WHIRL_FEM_ROTATION_HZ, 0, NULL, NULL, API_P_NOWHERE,
     "constant rotation speed omega of the BHA"},
    {"duration", API_P_QUANTITY, API_DIM_TIME, API_P_NULL_ABSENT | API_P_REQUIRED | API_P_LO_OPEN, 0,
     API_MAX_WHIRL_FEM_DURATION_S, 0, NULL, NULL, API_P_NOWHERE,
     "simulated time from rest; zero initial conditions, no gravity"},
    {"hht_alpha", API_P_QUANTITY, API_DIM_NONE, API_P_NULL_ABSENT, 0, 1.0 / 3.0, 0.1, NULL, NULL,
     API_P_NOWHERE, "numerical damping of eq. 6.5: spectral radius at infinity (1 - alpha)/(1 + alpha)"},
    {"tolerance", API_P_QUANTITY, API_DIM_NONE, API_P_NULL_ABSENT, 1e-8, 0.05, 1e-3, NULL, NULL,
     API_P_NOWHERE, "relative local error per time step"},
    {"settle_fraction", API_P_QUANTITY, API_DIM_NONE, API_P_NULL_ABSENT, 0.05, 0.9, 0.25, NULL, NULL,
     API_P_NOWHERE, "last part of the run analysed for the steady state"},
    {"output_points", API_P_INT, API_DIM_NONE, 0, 2, ENG_WHIRL_MAX_SAMPLES, API_DEFAULT_WHIRL_FEM_SAMPLES,
     NULL, NULL, API_P_NOWHERE, "stored samples of the time series"},
    {"contact", API_P_OBJECT, API_DIM_NONE, API_P_NULL_ABSENT | API_P_REQUIRED, 0, 0, 0, NULL, wf_contact,
     API_P_NOWHERE, "the disk-holewall contact element (sec. 6.3)"},
    {"side_force", API_P_OBJECT, API_DIM_NONE, API_P_NULL_ABSENT, 0, 0, 0, NULL, wf_side_force, API_P_NOWHERE,
     "a rotating side force at the contact point (eq. 6.53)"},
    {"structural_damping", API_P_OBJECT, API_DIM_NONE, API_P_NULL_ABSENT, 0, 0, 0, NULL, wf_damping,
     API_P_NOWHERE, "Rayleigh damping"},
    {"mesh", API_P_OBJECT, API_DIM_NONE, API_P_NULL_ABSENT, 0, 0, 0, NULL, wf_mesh, API_P_NOWHERE, NULL},
    API_PARAM_END};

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

/* ==== readers ======================================================================= */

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

/* contact.at below the bit, and wall_stiffness with a unit for a law that is not linear */
static int wf_contact_check(const json_t *params, const json_t *c, double L, api_error *err)
{
	const json_t *ct = json_object_get(c, "contact"), *atv = json_object_get(ct, "at");
	if (json_is_number(atv) && json_number_value(atv) > L) {
		/* not a cap: a point below the bit is not on the string */
		api_error_set(err, 422, "invalid_value", "params.contact.at",
			      "params.contact.at (%g m) lies below the bit: the string is %g m long (use "
			      "\"bit\" or a distance from the top up to %g m)",
			      json_number_value(atv), L, L);
		return -1;
	}
	if (json_number_value(json_object_get(ct, "exponent")) != 1.0) {
		/* k_e is in N/m^m: a number in SI, read again without units */
		api_path p;
		double ke;
		api_path_init(&p, "params.contact");
		return api_get_quantity(json_object_get(params, "contact"), "wall_stiffness", API_DIM_NONE,
					API_P_NULL_ABSENT | API_P_REQUIRED | API_P_LO_OPEN, 0,
					API_MAX_MAGNITUDE, 0, &p, &ke, NULL, err);
	}
	return 0;
}

int api_whirl_fem_normalise(const api_kind *k, const api_model *model, const json_t *params, json_t **canon,
			    api_error *err)
{
	api_path p;
	json_t *c = NULL;
	int rc = -1;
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
	double L = eng_model_length(&model->m);
	if (api_params_read(k->params, params, &p, &c, NULL, err) != 0 ||
	    wf_contact_check(params, c, L, err) != 0)
		goto out;
	/* the side force turns with the rotation unless its frequency is given */
	json_t *sf = json_object_get(c, "side_force");
	if (json_is_null(json_object_get(sf, "frequency")) &&
	    json_object_set(sf, "frequency", json_object_get(c, "rotation_speed")) != 0) {
		api_error_set(err, 500, "out_of_memory", "params", "out of memory reading params");
		goto out;
	}
	double hmax = num(json_object_get(c, "mesh"), "max_element_length");
	if (wf_nodes(model, hmax) > ENG_FEM3D_MAX_NODES) {
		api_error_set(err, 422, "limit_exceeded", "params.mesh.max_element_length",
			      "params.mesh.max_element_length: %g m elements on a %g m string need more "
			      "than %d nodes; use longer elements or model only the BHA",
			      hmax, L, ENG_FEM3D_MAX_NODES);
		goto out;
	}
	double dur = num(c, "duration");
	/* the engine's own checks, and what the beam model cannot honour, before queueing */
	eng_whirl_fem_params ep;
	wf_params(c, model, &ep);
	double hstep, nsteps;
	int st = eng_whirl_fem_min_steps(&ep, &hstep, &nsteps);
	if (st == ENG_OK && nsteps > (double)ENG_WHIRL_FEM_MAX_STEPS) {
		/* the step follows the fastest motion: the first bending mode in contact with a
		 * stiff wall can be far faster than the rotation */
		api_error_set(
		    err, 422, "too_costly", "params.duration",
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
	/* bench/bench_cost.c: 3 us per step and dof at the default tolerance 1e-3 (1.5 us ran
	 * 1.8 to 2x low), and a tighter tolerance takes more Newton iterations and smaller
	 * steps: +20 % per decade below 1e-3 (1e-6 ran 1.5x the default, 1e-8 about 2.3x) */
	double tol = num(canon, "tolerance");
	double tight = tol > 0 ? fmax(0.7, 1.0 + 0.2 * log10(1e-3 / tol)) : 1.0;
	return 0.01 + steps * ndof * 3.0e-6 * tight;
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
	json_t *res = NULL, *sim = NULL, *warnings = NULL;
	int rc = -1, bad = 0, st;
	*result = NULL;
	memset(&r, 0, sizeof r);
	if (!model) {
		api_error_set(err, 422, "missing_field", "model", "%s needs a model", k->name);
		return -1;
	}
	wf_params(canon, model, &p);
	/* at least 64 stored samples per period of the fastest motion the step follows (the
	 * rotation, the side force, the first bending mode in contact: eng_whirl_fem_min_steps) */
	double hstep = 0, nsteps = 0;
	if (eng_whirl_fem_min_steps(&p, &hstep, &nsteps) == ENG_OK && hstep > 0)
		p.output_points = api_whirl_points(p.output_points ? p.output_points : ENG_WHIRL_FEM_DEFAULT_POINTS,
						   p.duration, 1.0 / (ENG_WHIRL_FEM_STEPS_PER_PERIOD * hstep));
	if (!(warnings = json_array()))
		goto oom;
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
	json_t *sp = api_orbit_spectrum_json(s->time, s->x, s->y, s->nsamples, s->window_start);
	if (sp)
		put(sim, "spectrum", sp, &bad);
	put(sim, "contact_force_n", api_json_doubles(r.normal_force, s->nsamples, 1.0), &bad);
	put(sim, "friction_force_n", api_json_doubles(r.friction_force, s->nsamples, 1.0), &bad);
	put(sim, "contact_force_x_n", api_json_doubles(r.force_x, s->nsamples, 1.0), &bad);
	put(sim, "contact_force_y_n", api_json_doubles(r.force_y, s->nsamples, 1.0), &bad);
	if (!bad && api_whirl_sim_checks(sim, warnings, s, p.clearance, p.disk_radius + p.clearance) != 0)
		bad = 1;
	put(res, "simulation", sim, &bad);
	sim = NULL;
	put(res, "warnings", warnings, &bad);
	warnings = NULL;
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
	json_decref(warnings);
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
