/* tests/api/test_model.c: api_model_parse maps the request's model (DESIGN 5.2) onto
 * engine/eng.h's eng_model field by field, in SI, with the documented defaults. Values are
 * compared with the definitions of the units, exact but for the rounding to 12 significant
 * digits of the canonical form: a relative error of at most 5e-12. */
#include <math.h>
#include <string.h>

#include "api_int.h"
#include "check.h"

#define IN  0.0254
#define LBF (0.45359237 * 9.80665)

static int parse(const char *text, api_model *m, api_error *e)
{
	json_t *j = json_loads(text, JSON_REJECT_DUPLICATES, NULL);
	api_path p;
	api_path_init(&p, "model");
	int rc = j ? api_model_parse(j, &p, m, e) : -1;
	json_decref(j);
	return rc;
}

int main(void)
{
	api_model m;
	api_error e;
	const char *design =
	    "{\"material\": {\"youngs_modulus\": \"210 GPa\", \"shear_modulus\": \"81 GPa\","
	    " \"density\": \"7800 kg/m3\", \"poisson_ratio\": 0.3, \"shear_coefficient\": 0.5},"
	    "\"sections\": [{\"name\": \"kelly\", \"length\": \"5 m\", \"outer_diameter\": \"12 in\","
	    " \"inner_diameter\": \"2.8 in\"},"
	    " {\"name\": \"hwdp\", \"length\": \"600 m\", \"outer_diameter\": \"5 in\","
	    "  \"material\": {\"density\": \"8 g/cm3\", \"youngs_modulus\": \"29000 ksi\"}}],"
	    "\"components\": [{\"type\": \"stabilizer\", \"at\": \"3.81 m\", \"stiffness\": \"1e6 N/m\"},"
	    " {\"type\": \"shock_sub\", \"at\": \"529 m\", \"stiffness\": \"80000 lbf/in\", \"damping\": "
	    "\"800 N*s/m\"},"
	    " {\"type\": \"mass\", \"at\": \"100 m\", \"mass\": \"500 kg\", \"inertia\": \"3 kg*m2\"},"
	    " {\"type\": \"sensor\", \"name\": \"surface\", \"at\": \"10 m\"},"
	    " {\"type\": \"stabilizer\", \"at\": \"605 m\", \"stiffness\": \"rigid\"}],"
	    "\"top\": {\"axial\": {\"mass\": \"23765 kg\", \"stiffness\": \"1e7 N/m\", \"damping\": \"40000 "
	    "N*s/m\"},"
	    " \"torsional\": {\"inertia\": \"2000 kg*m2\", \"stiffness\": \"400 N*m/rad\", \"damping\": "
	    "\"8000 N*m*s/rad\"},"
	    " \"lateral\": {\"boundary\": \"clamped\"}},"
	    "\"bit\": {\"mass\": \"150 lbm\", \"axial\": \"free\", \"torsional\": \"fixed\", \"lateral\": "
	    "{\"lateral_stiffness\": \"1e5 N/m\"}},"
	    "\"mud\": {\"density\": \"10 ppg\", \"viscosity\": \"20 cP\"},"
	    "\"damping\": {\"model\": \"viscous\", \"coefficient\": \"100 N*s/m2\"},"
	    "\"curvature\": {\"ratio\": 0.4195}}";
	int rc = parse(design, &m, &e);
	CHECK(rc == 0, "the DESIGN 5.2 model parses (%s)", rc ? e.message : "ok");
	if (rc != 0)
		return check_done();
	const eng_section *s = m.m.sections;
	CHECK(m.m.nsections == 2 && strcmp(s[0].name, "kelly") == 0, "two sections, names kept");
	CHECK_REL(s[0].outer_diameter, 12 * IN, 5e-12, "12 in");
	CHECK_REL(s[0].inner_diameter, 2.8 * IN, 5e-12, "2.8 in");
	CHECK(s[1].inner_diameter == 0, "inner_diameter defaults to 0 (solid)");
	CHECK_REL(s[0].material.youngs_modulus, 210e9, 5e-12, "model material E");
	CHECK_REL(s[0].material.density, 7800, 5e-12, "model material density");
	CHECK_REL(s[1].material.density, 8000, 5e-12, "section material overrides density (8 g/cm3)");
	CHECK_REL(s[1].material.youngs_modulus, 29e6 * LBF / (IN * IN), 5e-12, "29000 ksi");
	CHECK_REL(s[1].material.shear_modulus, 81e9, 5e-12, "section material inherits G");
	CHECK_REL(s[1].material.shear_coefficient, 0.5, 5e-12, "section material inherits K");
	const eng_component *c = m.m.components;
	CHECK(m.m.ncomponents == 5, "five components");
	CHECK(c[0].type == ENG_COMP_STABILIZER && c[0].stiffness == 1e6 && c[0].damping == 0 &&
		  c[0].at == 3.81,
	      "stabilizer: 1e6 N/m at 3.81 m, no damping");
	CHECK(c[1].type == ENG_COMP_SHOCK_SUB &&
		  fabs(c[1].stiffness - 80000 * LBF / IN) <= 5e-12 * c[1].stiffness && c[1].damping == 800 &&
		  isinf(c[1].torsional_stiffness) && c[1].torsional_damping == 0,
	      "shock sub: 80000 lbf/in, 800 N s/m, torsionally rigid by default");
	CHECK(c[2].type == ENG_COMP_MASS && c[2].mass == 500 && c[2].inertia == 3, "mass 500 kg, 3 kg m2");
	CHECK(c[3].type == ENG_COMP_SENSOR && strcmp(c[3].name, "surface") == 0 && c[3].at == 10, "sensor");
	CHECK(c[4].type == ENG_COMP_STABILIZER && isinf(c[4].stiffness) && c[4].stiffness > 0,
	      "rigid stabilizer is +inf");
	CHECK(!m.m.top.axial.fixed && m.m.top.axial.mass == 23765 && m.m.top.axial.stiffness == 1e7 &&
		  m.m.top.axial.damping == 40000,
	      "top axial: hook mass, stiffness, damping");
	CHECK(m.m.top.torsional.mass == 2000 && m.m.top.torsional.stiffness == 400 &&
		  m.m.top.torsional.damping == 8000,
	      "top torsional: inertia in mass, stiffness, damping");
	CHECK(m.m.top.lateral.kind == ENG_LAT_CLAMPED, "top lateral clamped");
	CHECK_REL(m.m.bit.mass, 150 * 0.45359237, 5e-12, "bit mass 150 lbm");
	CHECK(m.m.bit.axial.mass == 0 && !m.m.bit.axial.fixed && m.m.bit.axial.stiffness == 0,
	      "bit axial free; the bit's mass is bit.mass only (not doubled in bit.axial.mass)");
	CHECK(m.m.bit.torsional.fixed, "bit torsional fixed");
	CHECK(m.m.bit.lateral.kind == ENG_LAT_SPRING && m.m.bit.lateral.lateral_stiffness == 1e5,
	      "bit lateral spring");
	CHECK(m.m.mud.present &&
		  fabs(m.m.mud.density - 10 * 0.45359237 / (231 * IN * IN * IN)) < 5e-12 * 1198.3 &&
		  fabs(m.m.mud.viscosity - 0.02) < 1e-15 && m.m.mud.added_mass_coefficient == 1.0,
	      "mud: 10 ppg, 20 cP, added mass coefficient 1 by default");
	CHECK(m.m.damping.model == ENG_DAMP_VISCOUS && m.m.damping.coefficient == 100, "viscous damping");
	CHECK(m.m.curvature.present && m.m.curvature.ratio == 0.4195 && m.m.curvature.radius == 0,
	      "curvature ratio");
	CHECK(eng_model_check(&m.m) == ENG_OK, "the engine's own guard accepts the parsed model");
	api_model_free(&m);

	/* defaults */
	rc = parse("{\"sections\":[{\"length\":2.385,\"outer_diameter\":0.2}]}", &m, &e);
	CHECK(rc == 0, "a model of one section parses");
	if (rc == 0) {
		const eng_material *mat = &m.m.sections[0].material;
		CHECK(mat->youngs_modulus == 210e9 && mat->shear_modulus == 81e9 && mat->density == 7850 &&
			  mat->poisson_ratio == 0.3 && mat->shear_coefficient == 0.5,
		      "default material: steel 210 GPa, 81 GPa, 7850 kg/m3, 0.3, 0.5");
		CHECK(m.m.ncomponents == 0 && m.m.components == NULL, "no components");
		CHECK(!m.m.top.axial.fixed && m.m.top.axial.stiffness == 0 &&
			  m.m.top.lateral.kind == ENG_LAT_FREE && !m.m.bit.torsional.fixed &&
			  m.m.bit.lateral.kind == ENG_LAT_FREE && m.m.bit.mass == 0,
		      "ends free by default");
		CHECK(!m.m.mud.present && !m.m.curvature.present && m.m.damping.model == ENG_DAMP_NONE,
		      "no mud, no curvature, no damping by default");
		api_model_free(&m);
	}
	/* squire_whitehouse and curvature radius */
	rc = parse(
	    "{\"sections\":[{\"length\":\"30 ft\",\"outer_diameter\":\"8 in\",\"inner_diameter\":\"3 in\"}],"
	    "\"mud\":{\"density\":\"1.2 g/cm3\",\"viscosity\":\"0.03 Pa*s\",\"added_mass_coefficient\":1.3},"
	    "\"damping\":{\"model\":\"squire_whitehouse\",\"k_gamma\":2.385},"
	    "\"curvature\":{\"radius\":\"573 m\"}}",
	    &m, &e);
	CHECK(rc == 0 && m.m.damping.model == ENG_DAMP_SQUIRE_WHITEHOUSE && m.m.damping.k_gamma == 2.385 &&
		  m.m.mud.added_mass_coefficient == 1.3 && m.m.curvature.radius == 573 &&
		  m.m.curvature.ratio == 0 && fabs(m.m.sections[0].length - 9.144) < 1e-12,
	      "squire_whitehouse with k_gamma, curvature radius, 30 ft (%s)", rc ? e.message : "ok");
	if (rc == 0)
		api_model_free(&m);
	return check_done();
}
