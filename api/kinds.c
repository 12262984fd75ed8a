/* api/kinds.c: THE table of job kinds (Redis' command table): one row per kind naming its
 * params, example, functions and batch headlines. A new kind is one row here plus its file.
 *
 * How to add a kind "family.name":
 *   1. api/kind_family.c (two-line header, equations cited) with
 *        - its params as a table of api_param rows (params.h; nested objects and arrays are
 *          sub-tables) and an example request text;
 *        - normalise: api_params_read(k->params, params, &p, canon, &engine_params, err),
 *          then only the checks between parameters or against the model (paths under
 *          "params"); canonical SI values, every default filled;
 *        - run(k, ctx, canon, &result, err): api_params_copy(k->params, canon, &ep), the
 *          engine call with ctx->ctl, the result JSON (api_json_doubles for arrays, "units"
 *          and "ignored" as the other kinds have them). ctx->model is the parsed model (NULL
 *          for API_KIND_NO_MODEL), ctx->uploads_dir the uploads folder for API_KIND_UPLOADS
 *          (read them through upload.h);
 *        - cost (seconds on one core, measured, with the margin said), and csv when the
 *          result has a table (NULL otherwise).
 *   2. Their declarations in kinds.h.
 *   3. One row below (the summary as an S_ macro) with its flags (API_KIND_NO_MODEL,
 *      API_KIND_MODEL_OPTIONAL, API_KIND_UPLOADS), and its headlines: the few numbers of a
 *      result a batch's CSV summary shows (api.h api_headline). The /api/v1/kinds document,
 *      the JSON Schema of its params, batch summaries and api_job_prepare/run pick it up
 *      from the row; server/ needs no edit.
 *   4. Caps in limits.h with their reasons; cases in tests/api/cases (accepted and refused,
 *      with code and path); a test of its results against a closed form or a thesis table.
 *      The table-driven tests need no edit: tests/api/test_kinds_run runs every row's
 *      example and checks its headlines and CSV, tests/api/test_params its generated schema.
 * Every kind's params are rows; the params_schema column is NULL (the schema is generated). */
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "kind_critical.h"
#include "kind_lateral.h"
#include "kinds.h"
#include "params.h"

static const eng_field field_axial = ENG_FIELD_AXIAL;
static const eng_field field_torsional = ENG_FIELD_TORSIONAL;

/* Summaries: what /api/v1/kinds shows first. */
#define S_MODAL_AXIAL                                                                               \
	"Axial natural frequencies, mode shapes, modal masses and stiffnesses of the string "       \
	"(thesis ch. 3, exact bar elements, none missed: Wittrick-Williams)"
#define S_MODAL_TORSIONAL                                                                           \
	"Torsional natural frequencies, mode shapes, modal inertias and stiffnesses of the string " \
	"(thesis ch. 3, rotary table at the top)"
#define S_MODAL_LATERAL                                                                             \
	"Lateral natural frequencies and mode shapes of the BHA (thesis ch. 4): rotating "          \
	"Timoshenko shaft with gyroscopic effects, WOB (uniform or distributed), stabilizers, mud " \
	"added mass, curvature"
#define S_CAMPBELL "Campbell diagram: lateral natural frequencies against rpm or WOB, modes tracked"
#define S_BUCKLING                                                                                  \
	"Critical loads and buckling shapes of the BHA (sec. 4.3, App. D), with stabilizers and "   \
	"compression distributed by the BHA's own weight"
#define S_RESPONSE_FREQUENCY                                                                        \
	"Frequency response of the axial or torsional string between two points (eq. 2.21, 3.8): " \
	"displacement, velocity, acceleration or force per unit input, frequency-dependent damping"
#define S_RESPONSE_TIME "Time response of the string to an input force history by FFT (eq. 2.29-2.30)"
#define S_SHOCK                                                                                     \
	"Shock-sub choice (sec. 3.2.7): bit displacement under a constant bit force and bit force " \
	"under a constant bit displacement, with and without candidate subs"
#define S_IDENTIFY_SURFACE                                                                          \
	"Bit force and displacement (axial) or torque and angle (torsional) from a force and "      \
	"motion measured at a sensor (sec. 3.2.6, eq. 3.9-3.11), from an uploaded log"
#define S_WHIRL_KIN                                                                                 \
	"Paths of the bit's cutters on the hole bottom for a whirling bit, hole lobes, overlap and " \
	"rolling factor (thesis sec. 5.2); no model"
#define S_WHIRL_LUMPED                                                                              \
	"Bit whirl of the lumped bit-holewall contact model: closed form (eq. 5.35-5.40) and "      \
	"adaptive time integration (eq. 5.31) to the steady regime; mass and stiffness from params " \
	"or the model's first lateral mode"
#define S_WHIRL_FEM                                                                                 \
	"Bit whirl of the model's BHA as 3D Timoshenko beams with the disk-holewall contact "      \
	"element (sec. 6.3), integrated by HHT-alpha (sec. 6.2.2) to the steady regime"
#define S_IDENTIFY_WHIRL                                                                            \
	"Bit rotation speed, whirl speed, whirl radius and regime from a downhole log of "          \
	"accelerometers or contact sensors (ch. 7), from an uploaded log"

#define S_CRITICAL                                                                                  \
	"Critical rotation speeds of the BHA per WOB (sec. 4.2.7): every mode x excitation order "  \
	"crossing, forward and backward whirl, bands to avoid and safe rpm windows"

#define S_STICK_SLIP                                                                                \
	"Torsional stick-slip in a surveyed well (issue 17): the torsional wave equation along its " \
	"characteristics, soft-string Coulomb friction, a top drive (PI, stiff, soft torque), a bit " \
	"law (Stribeck, Richard-Germay-Detournay), static analytics and linearised stability"

/* Headlines of a batch's CSV summary, per kind (api.h api_headline). */
#define HL_END {NULL, NULL, API_HEADLINE_VALUE, NULL}
static const api_headline h_modal[] = {
    {"first_frequency_hz", "modes[0].frequency_hz", API_HEADLINE_VALUE, NULL},
    {"modes_found", "modes", API_HEADLINE_LEN, NULL}, HL_END};
static const api_headline h_campbell[] = {
    {"first_frequency_hz", "curves[0].frequency_hz[0]", API_HEADLINE_VALUE, NULL}, HL_END};
static const api_headline h_buckling[] = {
    {"first_critical_load_n", "critical_loads[0].load_n", API_HEADLINE_VALUE, NULL}, HL_END};
static const api_headline h_rsp_freq[] = {
    {"peak_magnitude", "magnitude", API_HEADLINE_MAXABS, NULL},
    {"peak_frequency_hz", "frequency_hz", API_HEADLINE_ARGMAX, "magnitude"}, HL_END};
static const api_headline h_rsp_time[] = {{"max_abs_value", "value", API_HEADLINE_MAXABS, NULL}, HL_END};
static const api_headline h_shock[] = {{"cases", "cases", API_HEADLINE_LEN, NULL}, HL_END};
static const api_headline h_surface[] = {
    {"max_abs_bit_force_n", "bit_force", API_HEADLINE_MAXABS, NULL},
    {"max_abs_bit_displacement", "bit_displacement", API_HEADLINE_MAXABS, NULL}, HL_END};
static const api_headline h_whirl_kin[] = {{"hole_lobes", "hole_lobes", API_HEADLINE_VALUE, NULL}, HL_END};
static const api_headline h_whirl_lumped[] = {
    {"regime", "simulation.regime", API_HEADLINE_VALUE, NULL},
    {"whirl_speed_hz", "simulation.whirl_speed_hz", API_HEADLINE_VALUE, NULL},
    {"whirl_radius_m", "simulation.whirl_radius_m", API_HEADLINE_VALUE, NULL},
    {"closed_form_whirl_speed_hz", "closed_form.whirl_speed_hz", API_HEADLINE_VALUE, NULL}, HL_END};
static const api_headline h_whirl_fem[] = {
    {"regime", "simulation.regime", API_HEADLINE_VALUE, NULL},
    {"whirl_speed_hz", "simulation.whirl_speed_hz", API_HEADLINE_VALUE, NULL},
    {"whirl_radius_m", "simulation.whirl_radius_m", API_HEADLINE_VALUE, NULL}, HL_END};
static const api_headline h_identify_whirl[] = {
    {"regime", "regime", API_HEADLINE_VALUE, NULL},
    {"whirl_speed_hz", "whirl_speed_hz", API_HEADLINE_VALUE, NULL},
    {"whirl_radius_m", "whirl_radius_m", API_HEADLINE_VALUE, NULL},
    {"rotation_speed_hz", "rotation_speed_hz", API_HEADLINE_VALUE, NULL}, HL_END};

static const api_headline h_stick_slip[] = {
    {"regime", "regime", API_HEADLINE_VALUE, NULL},
    {"stick_slip_severity", "stick_slip_severity", API_HEADLINE_VALUE, NULL},
    {"bit_rpm_max", "bit_rpm_max", API_HEADLINE_VALUE, NULL},
    {"period_s", "period_s", API_HEADLINE_VALUE, NULL},
    {"stuck_fraction", "stuck_fraction", API_HEADLINE_VALUE, NULL},
    {"surface_torque_max_n_m", "surface_torque_max_n_m", API_HEADLINE_VALUE, NULL},
    {"critical_rpm", "stability.critical_rpm", API_HEADLINE_VALUE, NULL}, HL_END};

static const api_headline h_critical[] = {
    {"first_critical_rpm", "first_critical_rpm", API_HEADLINE_VALUE, NULL},
    {"safe_windows", "safe_windows", API_HEADLINE_VALUE, NULL},
    {"widest_safe_window_rpm", "widest_safe_window_rpm", API_HEADLINE_VALUE, NULL}, HL_END};

#define NO_MODEL  API_KIND_NO_MODEL
#define OPT_MODEL API_KIND_MODEL_OPTIONAL
#define UPLOADS	  API_KIND_UPLOADS
#define WELL	  API_KIND_WELL

/* clang-format off */
static const api_kind kinds[] = {
/*	 name                  summary               params                      params_schema                  example                         flags               normalise                         run                         check_upload                     csv                         cost                         headlines         data */
	{"modal.axial",        S_MODAL_AXIAL,        api_modal_bar_params,       NULL,                          api_modal_axial_example,        0,                  api_modal_bar_normalise,          api_modal_bar_run,          NULL,                            api_modal_csv,              api_modal_bar_cost,          h_modal,          &field_axial},
	{"modal.torsional",    S_MODAL_TORSIONAL,    api_modal_bar_params,       NULL,                          api_modal_torsional_example,    0,                  api_modal_bar_normalise,          api_modal_bar_run,          NULL,                            api_modal_csv,              api_modal_bar_cost,          h_modal,          &field_torsional},
	{"modal.lateral",      S_MODAL_LATERAL,      api_modal_lateral_params,   NULL,                          api_modal_lateral_example,      0,                  api_modal_lateral_normalise,      api_modal_lateral_run,      NULL,                            api_modal_lateral_csv,      api_modal_lateral_cost,      h_modal,          NULL},
	{"campbell.lateral",   S_CAMPBELL,           api_campbell_lateral_params, NULL,                         api_campbell_lateral_example,   0,                  api_campbell_lateral_normalise,   api_campbell_lateral_run,   NULL,                            api_campbell_lateral_csv,   api_campbell_lateral_cost,   h_campbell,       NULL},
	{"critical_speeds",    S_CRITICAL,           api_critical_params,        NULL,                          api_critical_example,           0,                  api_critical_normalise,           api_critical_run,           NULL,                            api_critical_csv,           api_critical_cost,           h_critical,       NULL},
	{"buckling",           S_BUCKLING,           api_buckling_params,        NULL,                          api_buckling_example,           0,                  api_buckling_normalise,           api_buckling_run,           NULL,                            api_buckling_csv,           api_buckling_cost,           h_buckling,       NULL},
	{"response.frequency", S_RESPONSE_FREQUENCY, api_response_frequency_params, NULL,                         api_response_frequency_example, 0,                  api_response_frequency_normalise, api_response_frequency_run, NULL,                            api_response_frequency_csv, api_response_frequency_cost, h_rsp_freq,       NULL},
	{"response.time",      S_RESPONSE_TIME,      api_response_time_params,   NULL,                          api_response_time_example,      0,                  api_response_time_normalise,      api_response_time_run,      NULL,                            api_response_time_csv,      api_response_time_cost,      h_rsp_time,       NULL},
	{"shock_absorber",     S_SHOCK,              api_shock_params,           NULL,                          api_shock_example,              0,                  api_shock_normalise,              api_shock_run,              NULL,                            api_shock_csv,              api_shock_cost,              h_shock,          NULL},
	{"identify.surface",   S_IDENTIFY_SURFACE,   api_identify_surface_params, NULL,                         api_identify_surface_example,   UPLOADS,            api_identify_surface_normalise,   api_identify_surface_run,   NULL,                            api_identify_surface_csv,   api_identify_surface_cost,   h_surface,        NULL},
	{"whirl.kinematics",   S_WHIRL_KIN,          api_whirl_kin_params,       NULL,                          api_whirl_kin_example,          NO_MODEL,           api_whirl_kin_normalise,          api_whirl_kin_run,          NULL,                            api_whirl_kin_csv,          api_whirl_kin_cost,          h_whirl_kin,      NULL},
	{"whirl.lumped",       S_WHIRL_LUMPED,       api_whirl_lumped_params,    NULL,                          api_whirl_lumped_example,       OPT_MODEL,          api_whirl_lumped_normalise,       api_whirl_lumped_run,       NULL,                            api_whirl_lumped_csv,       api_whirl_lumped_cost,       h_whirl_lumped,   NULL},
	{"whirl.fem",          S_WHIRL_FEM,          api_whirl_fem_params,       NULL,                          api_whirl_fem_example,          0,                  api_whirl_fem_normalise,          api_whirl_fem_run,          NULL,                            api_whirl_fem_csv,          api_whirl_fem_cost,          h_whirl_fem,      NULL},
	{"identify.whirl",     S_IDENTIFY_WHIRL,     api_identify_whirl_params,  NULL,                          api_identify_whirl_example,     NO_MODEL | UPLOADS, api_identify_whirl_normalise,     api_identify_whirl_run,     api_identify_whirl_check_upload, api_identify_whirl_csv,     api_identify_whirl_cost,     h_identify_whirl, NULL},
	{"torsional.stick_slip", S_STICK_SLIP,       api_stickslip_params,       NULL,                          api_stickslip_example,          WELL,               api_stickslip_normalise,          api_stickslip_run,          NULL,                            api_stickslip_csv,          api_stickslip_cost,          h_stick_slip,     NULL},
};
/* clang-format on */

#define NKINDS (sizeof kinds / sizeof kinds[0])

const char *api_kind_at(size_t i)
{
	return i < NKINDS ? kinds[i].name : NULL;
}

const api_headline *api_kind_headlines(const char *kind)
{
	const api_kind *k = api_kind_find(kind ? kind : "");
	return k ? k->headlines : NULL;
}

const api_kind *api_kind_find(const char *name)
{
	for (size_t i = 0; i < NKINDS; i++)
		if (strcmp(kinds[i].name, name) == 0)
			return &kinds[i];
	return NULL;
}

static pthread_once_t names_once = PTHREAD_ONCE_INIT;
static char names[1024];

static void build_names(void)
{
	size_t n = 0;
	for (size_t i = 0; i < NKINDS && n < sizeof names; i++) {
		int w = snprintf(names + n, sizeof names - n, "%s%s", i ? ", " : "", kinds[i].name);
		if (w < 0)
			break;
		n += (size_t)w;
	}
}

const char *api_kind_names(void)
{
	pthread_once(&names_once, build_names);
	return names;
}

static pthread_once_t doc_once = PTHREAD_ONCE_INIT;
static char *doc;
static const char doc_fallback[] = "{\"kinds\":[]}";

/* Built once from the table; the texts are parsed so that a broken schema shows up as a
 * test failure (test_validate checks every row) rather than as invalid JSON served. */
static void build_doc(void)
{
	json_t *root = json_object(), *arr = json_array();
	int bad = !root || !arr || json_object_set(root, "kinds", arr) != 0;
	for (size_t i = 0; i < NKINDS && !bad; i++) {
		json_t *schema = kinds[i].params ? api_params_schema(kinds[i].params)
						 : json_loads(kinds[i].params_schema, JSON_REJECT_DUPLICATES, NULL);
		json_t *example = json_loads(kinds[i].example, JSON_REJECT_DUPLICATES, NULL);
		json_t *row = json_pack("{s:s,s:s,s:o?,s:o?}", "kind", kinds[i].name, "summary",
					kinds[i].summary, "params_schema", schema, "example", example);
		if (!schema || !example || !row || json_array_append_new(arr, row) != 0)
			bad = 1;
	}
	if (!bad) {
		/* plain malloc copy: it lives for the process, whatever allocator jansson has */
		char *s = json_dumps(root, JSON_INDENT(1) | JSON_PRESERVE_ORDER);
		if (s) {
			size_t n = strlen(s) + 1;
			doc = malloc(n);
			if (doc)
				memcpy(doc, s, n);
			api_free(s);
		}
	}
	json_decref(arr);
	json_decref(root);
}

const char *api_kinds_json(void)
{
	pthread_once(&doc_once, build_doc);
	return doc ? doc : doc_fallback;
}
