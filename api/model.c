/* api/model.c: the drillstring model shared by every kind (DESIGN 5.2): parsed from JSON,
 * validated (unknown keys, units, finiteness, ranges, geometry) into engine/eng.h's
 * eng_model in SI, and written back in canonical form (defaults filled, SI numbers).
 *
 * Choices (documented here, binding for the canonical form):
 * - Default material: steel, E = 210 GPa, G = 81 GPa, density 7850 kg/m3, Poisson 0.3,
 *   shear coefficient 0.5. The thesis never prints the shear factor K of eq. 4.1; 0.5 is
 *   what the lateral case (cases/lateral-bha-table-4-1.json) states, and Cowper's formula
 *   for the thick tubes of a BHA (bore/outer 0.7 to 0.85, nu = 0.3) gives 0.52 to 0.54, so
 *   0.5 is the conservative round value. The thesis cases state 7800 kg/m3 explicitly.
 * - A section's "material" may give only some fields; the rest come from the model's.
 *   The canonical form carries the resolved material in every section, not the model's.
 * - inner_diameter defaults to 0 (a solid bar).
 * - top.axial / top.torsional / bit.axial / bit.torsional: "free", "fixed" or an object of
 *   springs (top: mass or inertia too). Canonical: "fixed" or the object with zeros filled.
 * - Default ends: free everywhere (top lateral "free"), bit mass and inertia 0, no mud, no
 *   curvature, damping "none". Canonical "mud" and "curvature" are null when absent.
 * - Mud: density required; viscosity 0 and added_mass_coefficient 1 (eq. 4.12: "usually
 *   equal to 1") by default. squire_whitehouse damping needs mud (eq. 3.4, 3.5 use rho_f).
 * - Components keep the order given (error paths stay those of the request).
 * - model.well (DESIGN 5.5): {"survey": [{"md", "inclination"[, "azimuth"]}...]}, stations
 *   strictly increasing in measured depth, inclination in [0, 180] deg, azimuth at every
 *   station or at none (unwrapped: 361 deg, not 1 deg, after 359 deg, since it is
 *   interpolated linearly). Only in the canonical form when given: a model without a well
 *   keeps the canonical form (and cache key) it had before wells existed. Kinds that do not
 *   honour it (all but torsional.stick_slip) list "model.well" in the result's "ignored". */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "api_int.h"
#include "params.h"
#include "units.h"

static const eng_material steel = {210e9, 81e9, 7850.0, 0.3, 0.5};

/* ---- shared small readers ---------------------------------------------------------- */

int api_get_int(const json_t *obj, const char *key, int def, int lo, int hi, api_path *p, int *out,
		api_error *err)
{
	const json_t *v = json_object_get(obj, key);
	size_t old = api_path_key(p, key);
	int rc = -1;
	if (!v) {
		*out = def;
		rc = 0;
		goto out;
	}
	double x = json_number_value(v);
	if (!json_is_number(v) || x != floor(x)) {
		api_error_set(err, 422, "invalid_value", p->s, "%s must be an integer", p->s);
		goto out;
	}
	if (x < lo || x > hi) {
		api_error_set(err, 422, x > hi ? "limit_exceeded" : "invalid_value", p->s,
			      "%s must be between %d and %d (got %.0f)", p->s, lo, hi, x);
		goto out;
	}
	*out = (int)x;
	rc = 0;
out:
	api_path_pop(p, old);
	return rc;
}

int api_get_string(const json_t *obj, const char *key, const char *def, size_t maxlen, api_path *p,
		   const char **out, api_error *err)
{
	const json_t *v = json_object_get(obj, key);
	size_t old = api_path_key(p, key);
	int rc = -1;
	if (!v) {
		if (!def) {
			api_error_set(err, 422, "missing_field", p->s, "%s is required", p->s);
			goto out;
		}
		*out = def;
		rc = 0;
		goto out;
	}
	if (!json_is_string(v)) {
		api_error_set(err, 422, "invalid_value", p->s, "%s must be a string", p->s);
		goto out;
	}
	if (json_string_length(v) > maxlen || strlen(json_string_value(v)) != json_string_length(v)) {
		api_error_set(err, 422, "limit_exceeded", p->s,
			      "%s must be at most %zu characters, without NUL bytes", p->s, maxlen);
		goto out;
	}
	*out = json_string_value(v);
	rc = 0;
out:
	api_path_pop(p, old);
	return rc;
}

/* One of the words in `words` (NULL-terminated); its index in *out. */
static int get_word(const json_t *v, const char *const *words, api_path *p, int *out, api_error *err)
{
	char list[256] = "";
	if (json_is_string(v))
		for (int i = 0; words[i]; i++)
			if (strcmp(json_string_value(v), words[i]) == 0) {
				*out = i;
				return 0;
			}
	for (int i = 0; words[i]; i++) {
		size_t n = strlen(list);
		snprintf(list + n, sizeof list - n, "%s\"%s\"", i ? ", " : "", words[i]);
	}
	api_error_set(err, 422, "invalid_value", p->s, "%s must be one of %s", p->s, list);
	return -1;
}

/* Adds key: value to obj, stealing value; records a memory failure in *oom. */
static void put(json_t *obj, const char *key, json_t *value, int *oom)
{
	if (!obj) {
		json_decref(value);
		*oom = 1;
	} else if (json_object_set_new(obj, key, value) != 0) {
		*oom = 1; /* json_object_set_new released value */
	}
}

/* ---- parts of the model ------------------------------------------------------------ */

/* A material: each value absent is the one the struct holds (the model's material for a
 * section, steel for the model's); poisson_ratio below 0.5. */
static int material_check(const api_param *row, api_pctx *c, api_path *p, api_error *err)
{
	if (json_number_value(json_object_get(c->canon, "poisson_ratio")) < 0.5)
		return 0;
	size_t old = api_path_key(p, "poisson_ratio");
	api_error_set(err, 422, "invalid_value", p->s, "%s must be smaller than 0.5 (an incompressible solid)",
		      p->s);
	api_path_pop(p, old);
	return -1;
}
static const api_param_ext material_ext = {.check = material_check};
static const api_param material_rows[] = {
    {"youngs_modulus", API_P_QUANTITY, API_DIM_PRESSURE, API_P_LO_OPEN | API_P_INHERIT, 0, API_MAX_MODULUS_PA, 0,
     NULL, NULL, API_P_AT(eng_material, youngs_modulus), "E (default: the model's material, or steel)"},
    {"shear_modulus", API_P_QUANTITY, API_DIM_PRESSURE, API_P_LO_OPEN | API_P_INHERIT, 0, API_MAX_MODULUS_PA, 0,
     NULL, NULL, API_P_AT(eng_material, shear_modulus), "G"},
    {"density", API_P_QUANTITY, API_DIM_DENSITY, API_P_LO_OPEN | API_P_INHERIT, 0, API_MAX_DENSITY_KG_M3, 0, NULL,
     NULL, API_P_AT(eng_material, density), "rho"},
    {"poisson_ratio", API_P_QUANTITY, API_DIM_NONE, API_P_INHERIT, 0, API_MAX_MAGNITUDE, 0, NULL, NULL,
     API_P_AT(eng_material, poisson_ratio), "nu, below 0.5"},
    {"shear_coefficient", API_P_QUANTITY, API_DIM_NONE, API_P_LO_OPEN | API_P_HI_INVALID | API_P_INHERIT, 0, 1.0,
     0, NULL, NULL, API_P_AT(eng_material, shear_coefficient), "Timoshenko shear coefficient"},
    API_PARAM_END_CHECK(material_ext)};

/* inner_diameter < outer_diameter */
static int bore_check(const api_param *row, api_pctx *c, api_path *p, api_error *err)
{
	char echo[96];
	if (json_number_value(json_object_get(c->canon, "inner_diameter")) <
	    json_number_value(json_object_get(c->canon, "outer_diameter")))
		return 0;
	/* the message echoes outer_diameter as the user wrote it */
	api_quantity_echo(json_object_get(c->in, "outer_diameter"), API_DIM_LENGTH, echo, sizeof echo);
	size_t old = api_path_key(p, "inner_diameter");
	api_error_set(err, 422, "invalid_value", p->s, "%s must be smaller than outer_diameter (%s)", p->s, echo);
	api_path_pop(p, old);
	return -1;
}
static const api_param_ext bore_ext = {.check = bore_check};
static const api_param section_rows[] = {
    {"name", API_P_STRING, API_DIM_NONE, 0, 0, API_MAX_NAME_CHARS, 0, NULL, NULL, API_P_NOWHERE,
     "the section's name"},
    {"length", API_P_QUANTITY, API_DIM_LENGTH, API_P_REQUIRED | API_P_LO_OPEN, 0, API_MAX_STRING_LENGTH_M, 0, NULL,
     NULL, API_P_AT(eng_section, length), "length along the string"},
    {"outer_diameter", API_P_QUANTITY, API_DIM_LENGTH, API_P_REQUIRED | API_P_LO_OPEN, 0, API_MAX_DIAMETER_M, 0,
     NULL, NULL, API_P_AT(eng_section, outer_diameter), "outer diameter"},
    {"inner_diameter", API_P_QUANTITY, API_DIM_LENGTH, API_P_EXT, 0, API_MAX_DIAMETER_M, 0, API_P_MORE(bore_ext),
     NULL, API_P_AT(eng_section, inner_diameter), "bore, below outer_diameter (0: solid)"},
    {"material", API_P_OBJECT, API_DIM_NONE, 0, 0, 0, 0, NULL, material_rows, API_P_AT(eng_section, material),
     "the section's material (default: the model's)"},
    API_PARAM_END};

/* The model's material (into *m, steel where absent); read for its values only (the
 * canonical form holds each section's). */
static int parse_material(const json_t *v, const eng_material *base, api_path *p, eng_material *m,
			  api_error *err)
{
	json_t *canon = NULL;
	*m = *base;
	int rc = api_params_read(material_rows, v, p, &canon, m, err);
	json_decref(canon);
	return rc;
}

static int parse_section(const json_t *v, const eng_material *base, api_path *p, eng_section *s,
			 json_t **canon, api_error *err)
{
	s->material = *base;
	if (api_params_read(section_rows, v, p, canon, s, err) != 0)
		return -1;
	snprintf(s->name, sizeof s->name, "%s", json_string_value(json_object_get(*canon, "name")));
	return 0;
}

static const char *const COMPONENT_TYPES[] = {"stabilizer", "shock_sub", "mass", "sensor", NULL};
enum { C_STAB = 1, C_SUB = 2, C_MASS = 4, C_SENSOR = 8 }; /* bits of COMPONENT_TYPES */

/* A component lies on the string (the model's sections, read before, give its length). */
static int at_check(const api_param *row, api_pctx *c, api_path *p, api_error *err)
{
	char echo[96];
	double length = eng_model_length(&c->model->m);
	if (!(json_number_value(json_object_get(c->canon, "at")) > length))
		return 0;
	size_t old = api_path_key(p, "at");
	api_quantity_echo(json_object_get(c->in, "at"), API_DIM_LENGTH, echo, sizeof echo);
	api_error_set(err, 422, "invalid_value", p->s, "%s (%s) lies below the bit: the string is %.12g m long",
		      p->s, echo, length);
	api_path_pop(p, old);
	return -1;
}

#define ONLY(w, r) {.when_on = "type", .on_words = COMPONENT_TYPES, .when = (w), .required_when = (r)}
static const api_param_ext at_ext = {.check = at_check}, stab_req = ONLY(C_STAB, C_STAB),
			   sub_req = ONLY(C_SUB, C_SUB), springs = ONLY(C_STAB | C_SUB, 0), sub_only = ONLY(C_SUB, 0),
			   mass_only = ONLY(C_MASS, 0);
#undef ONLY
#define CQ(key, dim, flags, def, ext, doc)                                                                   \
	{#key, API_P_QUANTITY, dim, (flags) | API_P_EXT, 0, API_MAX_MAGNITUDE, def, API_P_MORE(ext), NULL,    \
	 API_P_AT(eng_component, key), doc}
/* The keys a component takes follow its type (the others are unknown fields). */
static const api_param component_rows[] = {
    {"type", API_P_ENUM, API_DIM_NONE, API_P_REQUIRED, 0, API_MAX_STRING_CHARS, 0, COMPONENT_TYPES, NULL,
     API_P_NOWHERE, "stabilizer, shock_sub, mass or sensor"},
    {"name", API_P_STRING, API_DIM_NONE, 0, 0, API_MAX_NAME_CHARS, 0, NULL, NULL, API_P_NOWHERE,
     "the component's name"},
    {"at", API_P_QUANTITY, API_DIM_LENGTH, API_P_REQUIRED | API_P_EXT, 0, API_MAX_STRING_LENGTH_M, 0,
     API_P_MORE(at_ext), NULL, API_P_AT(eng_component, at), "length from the top, within the string"},
    CQ(stiffness, API_DIM_STIFFNESS, API_P_RIGID | API_P_LO_OPEN, 0, stab_req,
       "stabilizer: lateral spring to the hole wall (\"rigid\": pinned)"),
    CQ(stiffness, API_DIM_STIFFNESS, API_P_LO_OPEN, 0, sub_req, "shock sub: axial spring"),
    CQ(damping, API_DIM_DAMPING, 0, 0.0, springs, "lateral (stabilizer) or axial (shock sub) damping"),
    CQ(torsional_stiffness, API_DIM_ROT_STIFFNESS, API_P_RIGID | API_P_LO_OPEN, INFINITY, sub_only,
       "shock sub: torsional spring (default rigid)"),
    CQ(torsional_damping, API_DIM_ROT_DAMPING, 0, 0.0, sub_only, "shock sub: torsional damping"),
    CQ(mass, API_DIM_MASS, 0, 0.0, mass_only, "lumped mass"),
    CQ(inertia, API_DIM_INERTIA, 0, 0.0, mass_only, "its polar inertia"),
    API_PARAM_END};
#undef CQ

/* A component of the model r (its sections read) into c and its canonical form. */
static int parse_component(const json_t *v, const api_model *r, api_path *p, eng_component *c, json_t **canon,
			   api_error *err)
{
	static const eng_component_type types[] = {ENG_COMP_STABILIZER, ENG_COMP_SHOCK_SUB, ENG_COMP_MASS,
						   ENG_COMP_SENSOR};
	c->stiffness = c->torsional_stiffness = INFINITY; /* a stabilizer is torsionally rigid */
	if (api_params_read_model(component_rows, r, v, p, canon, c, err) != 0)
		return -1;
	const char *t = json_string_value(json_object_get(*canon, "type"));
	for (int i = 0; COMPONENT_TYPES[i]; i++)
		if (strcmp(t, COMPONENT_TYPES[i]) == 0)
			c->type = types[i];
	if (c->type == ENG_COMP_MASS || c->type == ENG_COMP_SENSOR)
		c->stiffness = c->torsional_stiffness = 0;
	snprintf(c->name, sizeof c->name, "%s", json_string_value(json_object_get(*canon, "name")));
	return 0;
}

/* An axial or torsional end. top: "mass"/"inertia" allowed; which: "axial"/"torsional". */
/* The springs of an axial or torsional end, {"mass" | "inertia" (top only), "stiffness",
 * "damping"}, by the end and its field. */
#define END_Q(key, dim, member, doc)                                                                         \
	{key, API_P_QUANTITY, dim, 0, 0, API_MAX_MAGNITUDE, 0.0, NULL, NULL, API_P_AT(eng_end1, member), doc}
#define END_SPRINGS(k, c)                                                                                    \
	END_Q("stiffness", k, stiffness, "spring to ground"), END_Q("damping", c, damping, "damper to ground"), \
	    API_PARAM_END
static const api_param end_rows[2][2][4] = {
    {{END_SPRINGS(API_DIM_STIFFNESS, API_DIM_DAMPING)},
     {END_SPRINGS(API_DIM_ROT_STIFFNESS, API_DIM_ROT_DAMPING)}},
    {{END_Q("mass", API_DIM_MASS, mass, "lumped mass (hook, travelling block)"),
      END_SPRINGS(API_DIM_STIFFNESS, API_DIM_DAMPING)},
     {END_Q("inertia", API_DIM_INERTIA, mass, "lumped polar inertia (rotary table, top drive)"),
      END_SPRINGS(API_DIM_ROT_STIFFNESS, API_DIM_ROT_DAMPING)}}};
#undef END_SPRINGS
#undef END_Q

/* An axial or torsional end: "free", "fixed" or its springs. top: "mass"/"inertia" allowed. */
static int parse_end1(const json_t *v, int top, int torsional, api_path *p, eng_end1 *e, json_t **canon,
		      api_error *err)
{
	static const char *const words[] = {"free", "fixed", NULL};
	memset(e, 0, sizeof *e);
	*canon = NULL;
	if (v && json_is_string(v)) {
		int w;
		if (get_word(v, words, p, &w, err) != 0)
			return -1;
		e->fixed = w == 1;
	} else if (v && !json_is_object(v)) {
		api_error_set(err, 422, "invalid_value", p->s, "%s must be \"free\", \"fixed\" or an object of springs",
			      p->s);
		return -1;
	}
	if (e->fixed) {
		*canon = json_string("fixed");
		return 0;
	}
	return api_params_read(end_rows[top != 0][torsional != 0], json_is_object(v) ? v : NULL, p, canon, e, err);
}

/* The springs of a lateral boundary: top {lateral_stiffness, rotational_stiffness}, bit
 * {lateral_stiffness}. */
#define LAT_Q(key, dim, doc)                                                                                 \
	{#key, API_P_QUANTITY, dim, 0, 0, API_MAX_MAGNITUDE, 0.0, NULL, NULL, API_P_AT(eng_end_lateral, key), doc}
static const api_param lat_rows[2][3] = {
    {LAT_Q(lateral_stiffness, API_DIM_STIFFNESS, "lateral spring to the hole"), API_PARAM_END},
    {LAT_Q(lateral_stiffness, API_DIM_STIFFNESS, "lateral spring"),
     LAT_Q(rotational_stiffness, API_DIM_ROT_STIFFNESS, "rotational spring"), API_PARAM_END}};
#undef LAT_Q

/* Lateral boundary: top {"boundary": word | {lateral_stiffness, rotational_stiffness}},
 * bit word | {lateral_stiffness}. v is the boundary value itself. */
static int parse_lateral(const json_t *v, int top, api_path *p, eng_end_lateral *e, json_t **canon,
			 api_error *err)
{
	static const char *const w_top[] = {"free", "clamped", "pinned", "guided", NULL};
	static const char *const w_bit[] = {"free", "clamped", "pinned", NULL};
	static const eng_lateral_bc bc[] = {ENG_LAT_FREE, ENG_LAT_CLAMPED, ENG_LAT_PINNED, ENG_LAT_GUIDED};
	memset(e, 0, sizeof *e);
	*canon = NULL;
	if (!v || json_is_string(v)) {
		int w = 0;
		if (v && get_word(v, top ? w_top : w_bit, p, &w, err) != 0)
			return -1;
		e->kind = bc[w];
		*canon = json_string((top ? w_top : w_bit)[w]);
		return 0;
	}
	if (!json_is_object(v)) {
		api_error_set(err, 422, "invalid_value", p->s,
			      "%s must be a boundary name or an object of springs", p->s);
		return -1;
	}
	if (api_params_read(lat_rows[top != 0], v, p, canon, e, err) != 0)
		return -1;
	e->kind = ENG_LAT_SPRING;
	return 0;
}

/* Parses field `key` of obj with fn-like code; helper macro keeps paths right. */
#define WITH_KEY(p, key, stmt)                                                                               \
	do {                                                                                                 \
		size_t old_ = api_path_key((p), (key));                                                      \
		int rc_ = (stmt);                                                                            \
		api_path_pop((p), old_);                                                                     \
		if (rc_ != 0)                                                                                \
			goto fail;                                                                           \
	} while (0)

static int parse_top(const json_t *v, api_path *p, eng_top *t, json_t **canon, api_error *err)
{
	static const char *const keys[] = {"axial", "torsional", "lateral", NULL};
	static const char *const k_lat[] = {"boundary", NULL};
	json_t *ax = NULL, *to = NULL, *la = NULL;
	const json_t *lat;
	int oom = 0;
	*canon = NULL;
	if (v && api_check_object(v, keys, p, err) != 0)
		return -1;
	WITH_KEY(p, "axial", parse_end1(json_object_get(v, "axial"), 1, 0, p, &t->axial, &ax, err));
	WITH_KEY(p, "torsional",
		 parse_end1(json_object_get(v, "torsional"), 1, 1, p, &t->torsional, &to, err));
	lat = json_object_get(v, "lateral");
	WITH_KEY(p, "lateral", lat ? api_check_object(lat, k_lat, p, err) : 0);
	{
		size_t o1 = api_path_key(p, "lateral"), o2 = api_path_key(p, "boundary");
		int rc = parse_lateral(json_object_get(lat, "boundary"), 1, p, &t->lateral, &la, err);
		api_path_pop(p, o2);
		api_path_pop(p, o1);
		if (rc != 0)
			goto fail;
	}
	*canon = json_object();
	put(*canon, "axial", ax, &oom);
	put(*canon, "torsional", to, &oom);
	ax = to = NULL;
	json_t *lo = json_object();
	put(lo, "boundary", la, &oom);
	la = NULL;
	put(*canon, "lateral", lo, &oom);
	if (oom) {
		json_decref(*canon);
		*canon = NULL;
		api_error_set(err, 500, "out_of_memory", p->s, "out of memory reading %s", p->s);
		return -1;
	}
	return 0;
fail:
	json_decref(ax);
	json_decref(to);
	json_decref(la);
	return -1;
}

static int parse_bit(const json_t *v, api_path *p, eng_bit *b, json_t **canon, api_error *err)
{
	static const char *const keys[] = {"mass", "inertia", "axial", "torsional", "lateral", NULL};
	json_t *ax = NULL, *to = NULL, *la = NULL;
	int oom = 0;
	*canon = NULL;
	if (v && api_check_object(v, keys, p, err) != 0)
		return -1;
	if (api_get_quantity(v, "mass", API_DIM_MASS, 0, 0, API_MAX_MAGNITUDE, 0.0, p, &b->mass, NULL, err) !=
		0 ||
	    api_get_quantity(v, "inertia", API_DIM_INERTIA, 0, 0, API_MAX_MAGNITUDE, 0.0, p, &b->inertia,
			     NULL, err) != 0)
		return -1;
	WITH_KEY(p, "axial", parse_end1(json_object_get(v, "axial"), 0, 0, p, &b->axial, &ax, err));
	WITH_KEY(p, "torsional",
		 parse_end1(json_object_get(v, "torsional"), 0, 1, p, &b->torsional, &to, err));
	WITH_KEY(p, "lateral", parse_lateral(json_object_get(v, "lateral"), 0, p, &b->lateral, &la, err));
	*canon = json_pack("{s:f,s:f}", "mass", b->mass, "inertia", b->inertia);
	put(*canon, "axial", ax, &oom);
	put(*canon, "torsional", to, &oom);
	put(*canon, "lateral", la, &oom);
	if (oom || !*canon) {
		json_decref(*canon);
		*canon = NULL;
		api_error_set(err, 500, "out_of_memory", p->s, "out of memory reading %s", p->s);
		return -1;
	}
	return 0;
fail:
	json_decref(ax);
	json_decref(to);
	json_decref(la);
	return -1;
}

static const api_param mud_rows[] = {
    {"density", API_P_QUANTITY, API_DIM_DENSITY, API_P_REQUIRED | API_P_LO_OPEN, 0, API_MAX_DENSITY_KG_M3, 0, NULL,
     NULL, API_P_AT(eng_mud, density), "mud density"},
    {"viscosity", API_P_QUANTITY, API_DIM_VISCOSITY, 0, 0, 1e6, 0.0, NULL, NULL, API_P_AT(eng_mud, viscosity),
     "dynamic viscosity (Squire-Whitehouse damping, eq. 3.4-3.5)"},
    {"added_mass_coefficient", API_P_QUANTITY, API_DIM_NONE, 0, 0, 100.0, 1.0, NULL, NULL,
     API_P_AT(eng_mud, added_mass_coefficient), "eq. 4.12"},
    API_PARAM_END};

/* model.mud: absent or null is no mud (canonical null). */
static int parse_mud(const json_t *v, api_path *p, eng_mud *m, json_t **canon, api_error *err)
{
	memset(m, 0, sizeof *m);
	if (!v || json_is_null(v)) {
		*canon = json_null();
		return 0;
	}
	if (api_params_read(mud_rows, v, p, canon, m, err) != 0)
		return -1;
	m->present = 1;
	return 0;
}

static const char *const DAMPING_MODELS[] = {"none", "viscous", "squire_whitehouse", NULL};
static const api_param_ext only_viscous = {.when_on = "model", .on_words = DAMPING_MODELS, .when = 2,
					   .required_when = 2},
			   only_sw = {.when_on = "model", .on_words = DAMPING_MODELS, .when = 4, .required_when = 4};
static const api_param damping_rows[] = {
    {"model", API_P_ENUM, API_DIM_NONE, API_P_REQUIRED, 0, API_MAX_STRING_CHARS, 0, DAMPING_MODELS, NULL,
     API_P_NOWHERE, "none, viscous (coefficient) or squire_whitehouse (k_gamma, needs model.mud)"},
    {"coefficient", API_P_QUANTITY, API_DIM_DIST_DAMPING, API_P_EXT, 0, API_MAX_MAGNITUDE, 0,
     API_P_MORE(only_viscous), NULL, API_P_AT(eng_damping, coefficient),
     "force per unit length per unit velocity (DESIGN 3.1)"},
    {"k_gamma", API_P_QUANTITY, API_DIM_NONE, API_P_EXT, 0, 3.0, 0, API_P_MORE(only_sw), NULL,
     API_P_AT(eng_damping, k_gamma), "Squire-Whitehouse radiation coefficient, eq. 3.4"},
    API_PARAM_END};

/* model.damping: absent is {"model": "none"}; squire_whitehouse needs the mud. */
static int parse_damping(const json_t *v, const eng_mud *mud, api_path *p, eng_damping *d, json_t **canon,
			 api_error *err)
{
	static const eng_damping_model models[] = {ENG_DAMP_NONE, ENG_DAMP_VISCOUS, ENG_DAMP_SQUIRE_WHITEHOUSE};
	memset(d, 0, sizeof *d);
	if (!v) {
		*canon = json_pack("{s:s}", "model", "none");
		return 0;
	}
	if (api_params_read(damping_rows, v, p, canon, d, err) != 0)
		return -1;
	const char *w = json_string_value(json_object_get(*canon, "model"));
	for (int i = 0; DAMPING_MODELS[i]; i++)
		if (strcmp(w, DAMPING_MODELS[i]) == 0)
			d->model = models[i];
	if (d->model == ENG_DAMP_SQUIRE_WHITEHOUSE && !mud->present) {
		size_t old = api_path_key(p, "model");
		api_error_set(err, 422, "missing_field", p->s,
			      "%s \"squire_whitehouse\" needs model.mud: the mud's density and viscosity enter "
			      "eq. 3.4 and 3.5",
			      p->s);
		api_path_pop(p, old);
		json_decref(*canon);
		*canon = NULL;
		return -1;
	}
	return 0;
}

/* curvature: exactly one of ratio and radius */
static int curvature_check(const api_param *row, api_pctx *c, api_path *p, api_error *err)
{
	if ((json_object_get(c->canon, "ratio") != NULL) != (json_object_get(c->canon, "radius") != NULL))
		return 0;
	api_error_set(err, 422, "invalid_value", p->s, "%s takes exactly one of ratio and radius", p->s);
	return -1;
}
static const api_param_ext curvature_ext = {.check = curvature_check};
static const api_param curvature_rows[] = {
    {"ratio", API_P_QUANTITY, API_DIM_NONE, API_P_OPTIONAL | API_P_LO_OPEN, 0, API_MAX_MAGNITUDE, 0, NULL, NULL,
     API_P_AT(eng_curvature, ratio), "curvature as a ratio; or radius"},
    {"radius", API_P_QUANTITY, API_DIM_LENGTH, API_P_OPTIONAL | API_P_LO_OPEN | API_P_EXT, 0, API_MAX_MAGNITUDE,
     0, API_P_MORE(curvature_ext), NULL, API_P_AT(eng_curvature, radius), "radius of curvature; or ratio"},
    API_PARAM_END};

/* model.curvature: absent or null is none (canonical null). */
static int parse_curvature(const json_t *v, api_path *p, eng_curvature *c, json_t **canon, api_error *err)
{
	memset(c, 0, sizeof *c);
	if (!v || json_is_null(v)) {
		*canon = json_null();
		return 0;
	}
	if (api_params_read(curvature_rows, v, p, canon, c, err) != 0)
		return -1;
	c->present = 1;
	return 0;
}

/* ---- model.well ------------------------------------------------------------------- */

static const api_param station_rows[] = {
    {"md", API_P_QUANTITY, API_DIM_LENGTH, API_P_REQUIRED, 0, API_MAX_STRING_LENGTH_M, 0, NULL, NULL,
     API_P_NOWHERE, "measured depth of the station from the top of the string"},
    {"inclination", API_P_QUANTITY, API_DIM_ANGLE, API_P_REQUIRED | API_P_HI_INVALID, 0, API_PI_CANONICAL, 0,
     NULL, NULL, API_P_NOWHERE, "inclination from the vertical, 0 to 180 deg"},
    {"azimuth", API_P_QUANTITY, API_DIM_ANGLE, API_P_NULL_DEFAULT | API_P_NO_LO, 0, 1e3, 0, NULL, NULL,
     API_P_NOWHERE, "azimuth, unwrapped (at every station or at none)"},
    API_PARAM_END};
static const api_param well_rows[] = {
    {"survey", API_P_ARRAY, API_DIM_NONE, API_P_REQUIRED, 1, API_MAX_SURVEY_STATIONS, 0, NULL, station_rows,
     API_P_NOWHERE, "survey stations, top to bottom, linearly interpolated in measured depth"},
    API_PARAM_END};

/* model.well (v may be NULL: no well) into r->survey and *canon (NULL when absent). */
static int parse_well(const json_t *v, api_path *p, api_model *r, json_t **canon, api_error *err)
{
	const json_t *st;
	int rc = -1, nazi = 0;
	size_t n;
	*canon = NULL;
	if (!v)
		return 0;
	if (api_params_read(well_rows, v, p, canon, NULL, err) != 0)
		goto out;
	st = json_object_get(*canon, "survey");
	n = json_array_size(st);
	r->well_md = api_calloc(n, sizeof(double));
	r->well_inc = api_calloc(n, sizeof(double));
	r->well_azi = api_calloc(n, sizeof(double));
	if (!r->well_md || !r->well_inc || !r->well_azi) {
		api_error_set(err, 500, "out_of_memory", p->s, "out of memory while reading %s", p->s);
		goto out;
	}
	for (size_t i = 0; i < n; i++) {
		const json_t *s = json_array_get(st, i), *az = json_object_get(s, "azimuth");
		size_t o1 = api_path_key(p, "survey"), o2 = api_path_index(p, i), o3 = 0;
		int bad = 0;
		r->well_md[i] = json_number_value(json_object_get(s, "md"));
		/* "180 deg" is stored as pi at canonical digits, a hair above M_PI */
		r->well_inc[i] = fmin(json_number_value(json_object_get(s, "inclination")), M_PI);
		r->well_azi[i] = json_number_value(az);
		nazi += json_is_number(az);
		if (i > 0 && !(r->well_md[i] > r->well_md[i - 1])) {
			o3 = api_path_key(p, "md");
			api_error_set(err, 422, "invalid_value", p->s,
				      "%s (%.12g m) must be deeper than the station above it (%.12g m): "
				      "survey stations increase in measured depth",
				      p->s, r->well_md[i], r->well_md[i - 1]);
			bad = 1;
		} else if (nazi != 0 && nazi != (int)i + 1) {
			o3 = api_path_key(p, "azimuth");
			api_error_set(err, 422, json_is_number(az) ? "invalid_value" : "missing_field", p->s,
				      "%s: give the azimuth at every survey station or at none", p->s);
			bad = 1;
		}
		if (bad)
			api_path_pop(p, o3);
		api_path_pop(p, o2);
		api_path_pop(p, o1);
		if (bad)
			goto out;
	}
	if (nazi == 0) {
		api_free(r->well_azi);
		r->well_azi = NULL;
	}
	r->survey.n = (int)n;
	r->survey.md = r->well_md;
	r->survey.inc = r->well_inc;
	r->survey.azi = r->well_azi;
	rc = 0;
out:
	if (rc != 0) {
		json_decref(*canon);
		*canon = NULL;
	}
	return rc;
}

/* ---- the model -------------------------------------------------------------------- */

void api_model_free(api_model *m)
{
	if (!m)
		return;
	api_free(m->well_md);
	api_free(m->well_inc);
	api_free(m->well_azi);
	api_free(m->sections);
	api_free(m->components);
	json_decref(m->canonical);
	memset(m, 0, sizeof *m);
}

/* The 500 of a memory failure while reading the model at p; returns -1. */
static int model_oom(api_path *p, api_error *err)
{
	api_error_set(err, 500, "out_of_memory", p->s, "out of memory while reading %s",
		      p->n ? p->s : "the model");
	return -1;
}

/* model.sections (required, 1 to API_MAX_SECTIONS) into r and its canonical form; *length
 * the string's length. 0, or -1 with err. */
static int parse_sections(const json_t *v, const eng_material *base, api_path *p, api_model *r,
			  double *length, api_error *err)
{
	const json_t *secs;
	json_t *part = NULL, *arr = NULL;
	int result = -1, oom = 0;
	size_t i, n;
	/* sections */
	secs = json_object_get(v, "sections");
	{
		size_t old = api_path_key(p, "sections");
		int bad = 0;
		if (!secs) {
			api_error_set(err, 422, "missing_field", p->s,
				      "%s is required: the string's sections from the top to the bit", p->s);
			bad = 1;
		} else if (!json_is_array(secs) || json_array_size(secs) == 0) {
			api_error_set(err, 422, "invalid_value", p->s,
				      "%s must be a non-empty array of sections", p->s);
			bad = 1;
		} else if (json_array_size(secs) > API_MAX_SECTIONS) {
			api_error_set(err, 422, "limit_exceeded", p->s,
				      "%s has %zu sections; at most %d are accepted", p->s,
				      json_array_size(secs), API_MAX_SECTIONS);
			bad = 1;
		}
		api_path_pop(p, old);
		if (bad)
			goto out;
	}
	n = json_array_size(secs);
	if (!(r->sections = api_calloc(n, sizeof *r->sections)) || !(arr = json_array()))
		goto oom;
	for (i = 0; i < n; i++) {
		size_t o1 = api_path_key(p, "sections"), o2 = api_path_index(p, i);
		int rc = parse_section(json_array_get(secs, i), base, p, &r->sections[i], &part, err);
		if (rc == 0) {
			*length += r->sections[i].length;
			if (*length > API_MAX_STRING_LENGTH_M) {
				api_error_set(err, 422, "limit_exceeded", p->s,
					      "the string is longer than %g m at %s", API_MAX_STRING_LENGTH_M,
					      p->s);
				rc = -1;
			}
		}
		api_path_pop(p, o2);
		api_path_pop(p, o1);
		if (rc != 0)
			goto out;
		int lost = !part || json_array_append_new(arr, part) != 0;
		part = NULL; /* json_array_append_new stole it, also on failure */
		if (lost)
			goto oom;
	}
	r->m.nsections = (int)n;
	r->m.sections = r->sections;
	put(r->canonical, "sections", arr, &oom);
	arr = NULL;

	result = oom ? model_oom(p, err) : 0;
	goto out;
oom:
	result = model_oom(p, err);
out:
	json_decref(part);
	json_decref(arr);
	return result;
}

/* model.components (optional, at most API_MAX_COMPONENTS, each above the bit of a string
 * of the given length) into r and its canonical form. 0, or -1 with err. */
static int parse_components(const json_t *v, api_path *p, api_model *r, api_error *err)
{
	const json_t *comps;
	json_t *part = NULL, *arr = NULL;
	int result = -1, oom = 0;
	size_t i, n;
	/* components */
	comps = json_object_get(v, "components");
	if (comps && (!json_is_array(comps) || json_array_size(comps) > API_MAX_COMPONENTS)) {
		size_t old = api_path_key(p, "components");
		if (!json_is_array(comps))
			api_error_set(err, 422, "invalid_value", p->s, "%s must be an array", p->s);
		else
			api_error_set(err, 422, "limit_exceeded", p->s,
				      "%s has %zu components; at most %d are accepted", p->s,
				      json_array_size(comps), API_MAX_COMPONENTS);
		api_path_pop(p, old);
		goto out;
	}
	n = json_array_size(comps);
	if ((n && !(r->components = api_calloc(n, sizeof *r->components))) || !(arr = json_array()))
		goto oom;
	for (i = 0; i < n; i++) {
		size_t o1 = api_path_key(p, "components"), o2 = api_path_index(p, i);
		int rc = parse_component(json_array_get(comps, i), r, p, &r->components[i], &part, err);
		api_path_pop(p, o2);
		api_path_pop(p, o1);
		if (rc != 0)
			goto out;
		int lost = json_array_append_new(arr, part) != 0;
		part = NULL; /* json_array_append_new stole it, also on failure */
		if (lost)
			goto oom;
	}
	r->m.ncomponents = (int)n;
	r->m.components = r->components;
	put(r->canonical, "components", arr, &oom);
	arr = NULL;

	result = oom ? model_oom(p, err) : 0;
	goto out;
oom:
	result = model_oom(p, err);
out:
	json_decref(part);
	json_decref(arr);
	return result;
}

int api_model_parse(const json_t *v, api_path *p, api_model *out, api_error *err)
{
	static const char *const keys[] = {"material", "sections", "components", "top", "bit",
					   "mud",      "damping",  "curvature",	 "well", NULL};
	api_model r;
	eng_material base = steel;
	const json_t *mat;
	json_t *part = NULL;
	int result = -1, oom = 0;
	double length = 0;

	memset(&r, 0, sizeof r);
	memset(out, 0, sizeof *out);
	if (api_check_object(v, keys, p, err) != 0)
		goto out;
	if (!(r.canonical = json_object()))
		goto oom;
	if ((mat = json_object_get(v, "material")))
		WITH_KEY(p, "material", parse_material(mat, &steel, p, &base, err));

	if (parse_sections(v, &base, p, &r, &length, err) != 0 ||
	    parse_components(v, p, &r, err) != 0)
		goto out;

	/* ends, mud, damping, curvature */
	WITH_KEY(p, "top", parse_top(json_object_get(v, "top"), p, &r.m.top, &part, err));
	put(r.canonical, "top", part, &oom);
	part = NULL;
	WITH_KEY(p, "bit", parse_bit(json_object_get(v, "bit"), p, &r.m.bit, &part, err));
	put(r.canonical, "bit", part, &oom);
	part = NULL;
	WITH_KEY(p, "mud", parse_mud(json_object_get(v, "mud"), p, &r.m.mud, &part, err));
	put(r.canonical, "mud", part, &oom);
	part = NULL;
	WITH_KEY(p, "damping",
		 parse_damping(json_object_get(v, "damping"), &r.m.mud, p, &r.m.damping, &part, err));
	put(r.canonical, "damping", part, &oom);
	part = NULL;
	WITH_KEY(p, "curvature",
		 parse_curvature(json_object_get(v, "curvature"), p, &r.m.curvature, &part, err));
	put(r.canonical, "curvature", part, &oom);
	part = NULL;
	WITH_KEY(p, "well", parse_well(json_object_get(v, "well"), p, &r, &part, err));
	if (part)
		put(r.canonical, "well", part, &oom);
	part = NULL;
	if (oom)
		goto oom;

	*out = r;
	memset(&r, 0, sizeof r);
	result = 0;
	goto out;
fail:
	goto out;
oom:
	result = model_oom(p, err);
out:
	json_decref(part);
	api_model_free(&r);
	return result;
}
