/* api/openapi.c: GET /api/v1/openapi.json (OpenAPI 3.1), generated from the kind table (the
 * params schemas /api/v1/kinds serves) and the result schemas declared below, one per kind. */
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "kinds.h"
#include "params.h"

/* ---- Result schemas: data, one row per kind (docs/API-results.md, DESIGN 5.4) ------------
 * Each names the binding fields of the kind's result with their types; a result may carry
 * more fields (additionalProperties is left open, DESIGN 5: "add fields freely").
 * tests/http/test_openapi.py validates every kind's actual result against its row. */
#define NUM    "{\"type\":[\"number\",\"null\"]}"
#define NUMS   "{\"type\":\"array\",\"items\":" NUM "}"
#define INT    "{\"type\":\"integer\"}"
#define STR    "{\"type\":\"string\"}"
#define SHAPE  "{\"type\":\"object\",\"required\":[\"at_m\",\"value\"],\"properties\":{\"at_m\":" NUMS ",\"value\":" NUMS "}}"
#define REGIME "{\"enum\":[\"forward_synchronous\",\"forward\",\"backward\",\"none\"]}"
#define WHIRL  "{\"enum\":[\"forward\",\"backward\",\"planar\"]}"
#define WARNINGS                                                                                         \
	"{\"type\":\"array\",\"items\":{\"type\":\"object\",\"required\":[\"code\",\"message\"],"       \
	"\"properties\":{\"code\":" STR ",\"message\":" STR "}}}"
#define WINDOW "{\"type\":\"object\",\"required\":[\"from_rpm\",\"to_rpm\"],\"properties\":{\"from_rpm\":" NUM ",\"to_rpm\":" NUM "}}"
#define CURVES                                                                                           \
	"{\"type\":\"array\",\"items\":{\"type\":\"object\",\"required\":[\"mode\",\"whirl\","         \
	"\"frequency_hz\"],\"properties\":{\"mode\":" INT ",\"whirl\":" WHIRL ",\"rpm\":" NUMS           \
	",\"wob_n\":" NUMS ",\"frequency_hz\":" NUMS "}}}"
#define CRITICALS                                                                                        \
	"\"critical_speeds\":{\"type\":\"array\",\"items\":{\"type\":\"object\",\"required\":[\"mode\"," \
	"\"whirl\",\"order\",\"rpm\",\"frequency_hz\",\"band_rpm\"],\"properties\":{\"mode\":" INT      \
	",\"whirl\":{\"enum\":[\"forward\",\"backward\"]},\"order\":" INT ",\"rpm\":{\"type\":\"number\"}," \
	"\"frequency_hz\":{\"type\":\"number\"},\"band_rpm\":{\"type\":\"array\",\"minItems\":2,"       \
	"\"maxItems\":2,\"items\":{\"type\":\"number\"}}}}},"                                            \
	"\"avoid_bands\":{\"type\":\"array\",\"items\":" WINDOW "},"                                    \
	"\"safe_windows\":{\"type\":\"array\",\"items\":" WINDOW "},"                                   \
	"\"first_critical_rpm\":" NUM ",\"widest_safe_window\":{\"oneOf\":[" WINDOW ",{\"type\":\"null\"}]}," \
	"\"buckled\":{\"type\":\"boolean\"}"
#define SIM                                                                                              \
	"{\"type\":\"object\",\"required\":[\"regime\",\"whirl_speed_hz\",\"whirl_radius_m\",\"time_s\","  \
	"\"x_m\",\"y_m\",\"contact\",\"contact_force_n\",\"clearance_m\",\"hole_radius_m\","              \
	"\"max_penetration_m\",\"samples_per_whirl_cycle\"],\"properties\":{\"regime\":" REGIME          \
	",\"whirl_speed_hz\":" NUM ",\"whirl_radius_m\":" NUM ",\"time_s\":" NUMS ",\"x_m\":" NUMS       \
	",\"y_m\":" NUMS ",\"contact\":{\"type\":\"boolean\"},\"contact_force_n\":" NUMS                 \
	",\"clearance_m\":{\"type\":\"number\"},\"hole_radius_m\":" NUM ",\"max_penetration_m\":"       \
	"{\"type\":\"number\"},\"samples_per_whirl_cycle\":" NUM "}}"
#define OBJ(req, props) "{\"type\":\"object\",\"required\":[" req "],\"properties\":{" props "}}"

static const struct {
	const char *kind, *schema;
} results[] = {
    {"modal.axial", NULL}, /* the three modal kinds share MODAL below */
    {"modal.torsional", NULL},
    {"modal.lateral", NULL},
    {"campbell.lateral",
     OBJ("\"sweep\",\"curves\"", "\"sweep\":{\"enum\":[\"rpm\",\"wob\"]},\"curves\":" CURVES "," CRITICALS)},
    {"critical_speeds",
     OBJ("\"rpm_from\",\"rpm_to\",\"margin\",\"orders\",\"axial_load\",\"wobs\",\"safe_at_all_wobs\","
	 "\"first_critical_rpm\",\"safe_windows\",\"widest_safe_window_rpm\"",
	 "\"rpm_from\":{\"type\":\"number\"},\"rpm_to\":{\"type\":\"number\"},\"margin\":{\"type\":\"number\"},"
	 "\"orders\":{\"type\":\"array\",\"items\":" INT "},\"axial_load\":{\"enum\":[\"uniform\",\"distributed\"]},"
	 "\"wobs\":{\"type\":\"array\",\"items\":" OBJ("\"wob_n\",\"buckled\",\"curves\",\"critical_speeds\","
						     "\"avoid_bands\",\"safe_windows\",\"first_critical_rpm\","
						     "\"widest_safe_window\"",
						     "\"wob_n\":{\"type\":\"number\"},\"curves\":" CURVES "," CRITICALS) "},"
	 "\"safe_at_all_wobs\":{\"type\":\"array\",\"items\":" WINDOW "},\"first_critical_rpm\":" NUM
	 ",\"safe_windows\":" INT ",\"widest_safe_window_rpm\":{\"type\":\"number\"}")},
    {"buckling",
     OBJ("\"critical_loads\"", "\"critical_loads\":{\"type\":\"array\",\"items\":" OBJ(
				   "\"index\",\"load_n\",\"shape\"",
				   "\"index\":" INT ",\"load_n\":{\"type\":\"number\"},\"shape\":" SHAPE) "}")},
    {"response.frequency",
     OBJ("\"frequency_hz\",\"magnitude\",\"phase_rad\"",
	 "\"frequency_hz\":" NUMS ",\"magnitude\":" NUMS ",\"phase_rad\":" NUMS)},
    {"response.time", OBJ("\"time_s\",\"value\"", "\"time_s\":" NUMS ",\"value\":" NUMS)},
    {"shock_absorber",
     OBJ("\"cases\"", "\"cases\":{\"type\":\"array\",\"items\":" OBJ(
			  "\"name\",\"frequency_hz\",\"bit_displacement\",\"bit_force\"",
			  "\"name\":" STR ",\"frequency_hz\":" NUMS ",\"bit_displacement\":" NUMS ",\"bit_force\":" NUMS) "}")},
    {"identify.surface",
     OBJ("\"time_s\",\"bit_force\",\"bit_displacement\"",
	 "\"time_s\":" NUMS ",\"bit_force\":" NUMS ",\"bit_displacement\":" NUMS)},
    {"whirl.kinematics",
     OBJ("\"paths\",\"hole_lobes\"",
	 "\"paths\":{\"type\":\"array\",\"items\":" OBJ("\"cutter_radius_m\",\"x_m\",\"y_m\"",
						       "\"cutter_radius_m\":{\"type\":\"number\"},\"x_m\":" NUMS
						       ",\"y_m\":" NUMS) "},\"hole_lobes\":" NUM)},
    {"whirl.lumped",
     OBJ("\"closed_form\",\"simulation\",\"warnings\"",
	 "\"closed_form\":" OBJ("\"whirl_speed_hz\",\"whirl_radius_m\"",
				"\"whirl_speed_hz\":" NUM ",\"whirl_radius_m\":" NUM) ",\"simulation\":" SIM
	 ",\"warnings\":" WARNINGS)},
    {"whirl.fem", OBJ("\"simulation\",\"warnings\"", "\"simulation\":" SIM ",\"warnings\":" WARNINGS)},
    {"identify.whirl",
     OBJ("\"rotation_speed_hz\",\"whirl_speed_hz\",\"whirl_radius_m\",\"regime\",\"warnings\","
	 "\"spectrum_two_sided\"",
	 "\"rotation_speed_hz\":" NUM ",\"whirl_speed_hz\":" NUM ",\"whirl_radius_m\":" NUM ",\"regime\":" REGIME
	 ",\"warnings\":" WARNINGS ",\"spectrum_two_sided\":{\"oneOf\":[" OBJ(
	     "\"frequency_hz\",\"psd\"", "\"frequency_hz\":" NUMS ",\"psd\":" NUMS) ",{\"type\":\"null\"}]},"
	 "\"bit_frame\":" OBJ("\"time_s\",\"x_m_s2\",\"y_m_s2\"",
			      "\"time_s\":" NUMS ",\"x_m_s2\":" NUMS ",\"y_m_s2\":" NUMS))},
    {"torsional.stick_slip",
     OBJ("\"time_s\",\"bit_rpm\",\"regime\",\"stick_slip_severity\",\"period_s\","
	 "\"static_friction_torque_n_m\",\"twist_at_breakover_rad\",\"rotating_friction_torque_n_m\"",
	 "\"time_s\":" NUMS ",\"bit_rpm\":" NUMS ",\"regime\":" STR ",\"stick_slip_severity\":" NUM
	 ",\"period_s\":" NUM ",\"static_friction_torque_n_m\":" NUM ",\"twist_at_breakover_rad\":" NUM
	 ",\"rotating_friction_torque_n_m\":" NUM)},
};
static const char modal_result[] = OBJ(
    "\"modes\"", "\"modes\":{\"type\":\"array\",\"items\":" OBJ(
		     "\"index\",\"frequency_hz\",\"modal_mass\",\"modal_stiffness\",\"shape\"",
		     "\"index\":" INT ",\"frequency_hz\":" NUM ",\"modal_mass\":" NUM ",\"modal_stiffness\":" NUM
		     ",\"shape\":" SHAPE) "}");

/* The model (DESIGN 5.2), as model.c reads it: data, like the result schemas. */
#define Q "{\"type\":[\"number\",\"string\"]}"
static const char model_schema[] =
    "{\"type\":\"object\",\"additionalProperties\":false,\"required\":[\"sections\"],\"properties\":{"
    "\"material\":{\"$ref\":\"#/components/schemas/Material\"},"
    "\"sections\":{\"type\":\"array\",\"minItems\":1,\"items\":{\"type\":\"object\",\"additionalProperties\":false,"
    "\"required\":[\"length\",\"outer_diameter\"],\"properties\":{\"name\":" STR ",\"length\":" Q
    ",\"outer_diameter\":" Q ",\"inner_diameter\":" Q ",\"material\":{\"$ref\":\"#/components/schemas/Material\"}}}},"
    "\"components\":{\"type\":\"array\",\"items\":{\"type\":\"object\",\"required\":[\"type\",\"at\"],"
    "\"properties\":{\"type\":{\"enum\":[\"stabilizer\",\"shock_sub\",\"mass\",\"sensor\"]},\"at\":" Q "}}},"
    "\"top\":{\"type\":\"object\"},\"bit\":{\"type\":\"object\"},\"mud\":{\"type\":[\"object\",\"null\"]},"
    "\"damping\":{\"type\":\"object\"},\"curvature\":{\"type\":[\"object\",\"null\"]},"
    "\"well\":{\"type\":[\"object\",\"null\"]}},"
    "\"description\":\"the drillstring model (DESIGN 5.2); absent material: steel, E 210 GPa, G 81 GPa, "
    "7850 kg/m3, Poisson 0.3, shear coefficient 0.5\"}";
static const char material_schema[] =
    "{\"type\":\"object\",\"additionalProperties\":false,\"properties\":{\"youngs_modulus\":" Q
    ",\"shear_modulus\":" Q ",\"density\":" Q ",\"poisson_ratio\":{\"type\":\"number\"},"
    "\"shear_coefficient\":{\"type\":\"number\"}}}";
static const char error_schema[] =
    "{\"type\":\"object\",\"required\":[\"error\"],\"properties\":{\"error\":{\"type\":\"object\","
    "\"required\":[\"code\",\"message\"],\"properties\":{\"code\":" STR ",\"message\":" STR
    ",\"path\":" STR "}}}}";
static const char job_schema[] =
    "{\"type\":\"object\",\"required\":[\"id\",\"kind\",\"status\",\"progress\",\"cached\",\"created_at\",\"links\"],"
    "\"properties\":{\"id\":" STR ",\"kind\":" STR ",\"status\":{\"enum\":[\"queued\",\"running\",\"succeeded\","
    "\"failed\",\"cancelled\"]},\"progress\":{\"type\":\"number\"},\"cached\":{\"type\":\"boolean\"},"
    "\"links\":{\"type\":\"object\"}}}";
#undef Q

/* Where a kind's result schema is: its row, the modal one, or NULL (none declared). */
const char *api_kind_result_schema(const char *kind)
{
	for (size_t i = 0; i < sizeof results / sizeof results[0]; i++)
		if (strcmp(results[i].kind, kind) == 0)
			return results[i].schema ? results[i].schema : modal_result;
	return NULL;
}

/* ---- The document ------------------------------------------------------------------------ */

static json_t *ref(const char *name)
{
	char b[160];
	snprintf(b, sizeof b, "#/components/schemas/%s", name);
	return json_pack("{s:s}", "$ref", b);
}

static json_t *response(const char *desc, json_t *schema)
{
	return json_pack("{s:s,s:{s:{s:o}}}", "description", desc, "content", "application/json", "schema",
			 schema ? schema : json_object());
}

/* An operation: summary, 200/201 body schema, the error responses. */
static json_t *op(const char *summary, const char *code, json_t *ok, int with_id)
{
	json_t *o = json_pack("{s:s,s:{s:o,s:o}}", "summary", summary, "responses", code, response(summary, ok),
			      "default", response("an error", ref("Error")));
	if (o && with_id)
		json_object_set_new(o, "parameters",
				    json_pack("[{s:s,s:s,s:b,s:{s:s}}]", "name", "id", "in", "path", "required", 1,
					      "schema", "type", "string"));
	return o;
}

static pthread_once_t once = PTHREAD_ONCE_INIT;
static char *doc;

static void build(void)
{
	json_t *kinds = json_loads(api_kinds_json(), JSON_REJECT_DUPLICATES, NULL);
	json_t *schemas = json_object(), *req_any = json_array(), *res_any = json_array(), *root = NULL;
	int bad = !kinds || !schemas || !req_any || !res_any;
	size_t i;
	json_t *k;
	bad |= json_object_set_new(schemas, "Model", json_loads(model_schema, 0, NULL)) != 0;
	bad |= json_object_set_new(schemas, "Material", json_loads(material_schema, 0, NULL)) != 0;
	bad |= json_object_set_new(schemas, "Error", json_loads(error_schema, 0, NULL)) != 0;
	bad |= json_object_set_new(schemas, "Job", json_loads(job_schema, 0, NULL)) != 0;
	json_array_foreach(json_object_get(kinds, "kinds"), i, k)
	{
		const char *name = json_string_value(json_object_get(k, "kind"));
		const api_kind *row = api_kind_find(name ? name : "");
		const char *rs = api_kind_result_schema(name ? name : "");
		json_t *ps = json_deep_copy(json_object_get(k, "params_schema"));
		char pn[96], rn[96], qn[96];
		if (!row || !rs || !ps) {
			json_decref(ps);
			bad = 1;
			break;
		}
		json_object_del(ps, "$schema"); /* the document's dialect is 2020-12 already */
		snprintf(pn, sizeof pn, "%s.params", name);
		snprintf(rn, sizeof rn, "%s.result", name);
		snprintf(qn, sizeof qn, "%s.request", name);
		json_t *req = json_pack("{s:s,s:b,s:[s],s:{s:{s:s},s:o,s:o,s:{s:s}},s:s,s:O?}", "type", "object",
					"additionalProperties", 0, "required", "kind", "properties", "kind", "const",
					name, "model", ref("Model"), "params", ref(pn), "label", "type", "string",
					"description", json_string_value(json_object_get(k, "summary")), "example",
					json_object_get(k, "example"));
		if (req && !(row->flags & API_KIND_NO_MODEL) && !(row->flags & API_KIND_MODEL_OPTIONAL))
			json_array_append_new(json_object_get(req, "required"), json_string("model"));
		bad |= json_object_set_new(schemas, pn, ps) != 0;
		bad |= json_object_set_new(schemas, rn, json_loads(rs, 0, NULL)) != 0;
		bad |= json_object_set_new(schemas, qn, req) != 0;
		bad |= json_array_append_new(req_any, ref(qn)) != 0 || json_array_append_new(res_any, ref(rn)) != 0;
	}
	if (!bad) {
		json_t *paths = json_pack(
		    "{s:{s:o,s:o},s:{s:o,s:o},s:{s:o},s:{s:o},s:{s:o,s:o},s:{s:o},s:{s:o},s:{s:o},s:{s:o},s:{s:o}}",
		    "/api/v1/jobs", "get", op("jobs, newest first", "200", NULL, 0), "post",
		    op("submit a job", "201", ref("Job"), 0), "/api/v1/jobs/{id}", "get",
		    op("the job", "200", ref("Job"), 1), "delete", op("cancel the job", "200", ref("Job"), 1),
		    "/api/v1/jobs/{id}/result", "get", op("the result (?format=csv: the table)", "200",
							   json_pack("{s:O}", "oneOf", res_any), 1),
		    "/api/v1/jobs/{id}/request", "get",
		    op("the canonical request the job ran: SI numbers, every default filled", "200",
		       json_pack("{s:O}", "oneOf", req_any), 1),
		    "/api/v1/batches", "get", op("batches, newest first (?limit, ?before)", "200", NULL, 0), "post",
		    op("submit a batch", "201", NULL, 0), "/api/v1/batches/{id}", "get",
		    op("the batch (?format=csv: its summary)", "200", NULL, 1), "/api/v1/uploads", "post",
		    op("upload a CSV or LAS 2.0 log", "201", NULL, 0), "/api/v1/kinds", "get",
		    op("every kind: summary, params schema, example", "200", NULL, 0), "/api/v1/units", "get",
		    op("the unit table", "200", NULL, 0), "/api/v1/health", "get",
		    op("health", "200", NULL, 0));
		json_t *post = json_object_get(json_object_get(paths, "/api/v1/jobs"), "post");
		if (post)
			json_object_set_new(post, "requestBody",
					    json_pack("{s:b,s:{s:{s:{s:O}}}}", "required", 1, "content",
						      "application/json", "schema", "oneOf", req_any));
		root = json_pack("{s:s,s:{s:s,s:s,s:s},s:s,s:o,s:{s:O}}", "openapi", "3.1.0", "info", "title",
				 "drilldyn", "version", api_version(), "description",
				 "drillstring dynamics jobs (DESIGN 5); generated from the kind table",
				 "jsonSchemaDialect", "https://json-schema.org/draft/2020-12/schema", "paths", paths,
				 "components", "schemas", schemas);
	}
	if (root) {
		char *s = json_dumps(root, JSON_INDENT(1) | JSON_PRESERVE_ORDER);
		if (s) {
			size_t n = strlen(s) + 1;
			doc = malloc(n); /* plain malloc: it lives for the process */
			if (doc)
				memcpy(doc, s, n);
			api_free(s);
		}
	}
	json_decref(root);
	json_decref(kinds);
	json_decref(schemas);
	json_decref(req_any);
	json_decref(res_any);
}

const char *api_openapi_json(void)
{
	pthread_once(&once, build);
	return doc ? doc : "{}";
}
