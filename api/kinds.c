/* api/kinds.c: THE table of job kinds (Redis' command table): one row per kind naming its
 * schema, example and functions. A new kind is one row here plus its own file. */
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "kind_lateral.h"
#include "kinds.h"

static const eng_field field_axial = ENG_FIELD_AXIAL;
static const eng_field field_torsional = ENG_FIELD_TORSIONAL;

/* identify.whirl's run_upload takes no model (the kind has none): adapt it to the row. */
static int identify_whirl_run_upload(const api_kind *k, const api_model *model, const json_t *canon,
				     const char *uploads_dir, const eng_control *ctl, json_t **result,
				     api_error *err)
{
	(void)model;
	return api_identify_whirl_run_upload(k, canon, uploads_dir, ctl, result, err);
}

static const api_kind kinds[] = {
    {
	.name = "modal.axial",
	.summary = "Axial natural frequencies, mode shapes, modal masses and stiffnesses of the "
		   "string (thesis ch. 3, exact bar elements, none missed: Wittrick-Williams)",
	.params_schema = api_modal_bar_schema,
	.example = api_modal_axial_example,
	.normalise = api_modal_bar_normalise,
	.run = api_modal_bar_run,
	.csv = api_modal_csv,
	.cost = api_modal_bar_cost,
	.data = &field_axial,
    },
    {
	.name = "modal.torsional",
	.summary = "Torsional natural frequencies, mode shapes, modal inertias and stiffnesses "
		   "of the string (thesis ch. 3, rotary table at the top)",
	.params_schema = api_modal_bar_schema,
	.example = api_modal_torsional_example,
	.normalise = api_modal_bar_normalise,
	.run = api_modal_bar_run,
	.csv = api_modal_csv,
	.cost = api_modal_bar_cost,
	.data = &field_torsional,
    },
    {
	.name = "whirl.kinematics",
	.summary = "Paths of the bit's cutters on the hole bottom for a whirling bit, hole "
		   "lobes, overlap and rolling factor (thesis sec. 5.2); no model",
	.params_schema = api_whirl_kin_schema,
	.example = api_whirl_kin_example,
	.flags = API_KIND_NO_MODEL,
	.normalise = api_whirl_kin_normalise,
	.run = api_whirl_kin_run,
	.csv = api_whirl_kin_csv,
	.cost = api_whirl_kin_cost,
    },
    {
	.name = "whirl.lumped",
	.summary = "Bit whirl of the lumped bit-holewall contact model: closed form (eq. "
		   "5.35-5.40) and adaptive time integration (eq. 5.31) to the steady regime; "
		   "mass and stiffness from params or the model's first lateral mode",
	.params_schema = api_whirl_lumped_schema,
	.example = api_whirl_lumped_example,
	.flags = API_KIND_MODEL_OPTIONAL,
	.normalise = api_whirl_lumped_normalise,
	.run = api_whirl_lumped_run,
	.csv = api_whirl_lumped_csv,
	.cost = api_whirl_lumped_cost,
    },
    {
	.name = "response.frequency",
	.summary = "Frequency response of the axial or torsional string between two points "
		   "(eq. 2.21, 3.8): displacement, velocity, acceleration or force per unit "
		   "input, with frequency-dependent damping",
	.params_schema = api_response_frequency_schema,
	.example = api_response_frequency_example,
	.normalise = api_response_frequency_normalise,
	.run = api_response_frequency_run,
	.csv = api_response_frequency_csv,
	.cost = api_response_frequency_cost,
    },
    {
	.name = "response.time",
	.summary = "Time response of the string to an input force history by FFT (eq. "
		   "2.29-2.30)",
	.params_schema = api_response_time_schema,
	.example = api_response_time_example,
	.normalise = api_response_time_normalise,
	.run = api_response_time_run,
	.csv = api_response_time_csv,
	.cost = api_response_time_cost,
    },
    {
	.name = "shock_absorber",
	.summary = "Shock-sub choice (sec. 3.2.7): bit displacement under a constant bit "
		   "force and bit force under a constant bit displacement, with and without "
		   "candidate subs",
	.params_schema = api_shock_schema,
	.example = api_shock_example,
	.normalise = api_shock_normalise,
	.run = api_shock_run,
	.csv = api_shock_csv,
	.cost = api_shock_cost,
    },
    {
	.name = "identify.surface",
	.summary = "Bit force and displacement (axial) or torque and angle (torsional) from "
		   "a force and motion measured at a sensor (sec. 3.2.6, eq. 3.9-3.11), from "
		   "an uploaded log",
	.params_schema = api_identify_surface_schema,
	.example = api_identify_surface_example,
	.normalise = api_identify_surface_normalise,
	.run = api_identify_surface_run,
	.run_upload = api_identify_surface_run_upload,
	.csv = api_identify_surface_csv,
	.cost = api_identify_surface_cost,
    },
    {
	.name = "identify.whirl",
	.summary = "Bit rotation speed, whirl speed, whirl radius and regime from a downhole "
		   "log of accelerometers or contact sensors (ch. 7), from an uploaded log",
	.params_schema = api_identify_whirl_schema,
	.example = api_identify_whirl_example,
	.flags = API_KIND_NO_MODEL,
	.normalise = api_identify_whirl_normalise,
	.run = api_identify_whirl_run,
	.run_upload = identify_whirl_run_upload,
	.csv = api_identify_whirl_csv,
	.cost = api_identify_whirl_cost,
    },
};

#define NKINDS (sizeof kinds / sizeof kinds[0])

const api_kind *api_kind_find(const char *name)
{
	for (size_t i = 0; i < NKINDS; i++)
		if (strcmp(kinds[i].name, name) == 0)
			return &kinds[i];
	return NULL;
}

static pthread_once_t names_once = PTHREAD_ONCE_INIT;
static char names[512];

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
		json_t *schema = json_loads(kinds[i].params_schema, JSON_REJECT_DUPLICATES, NULL);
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
