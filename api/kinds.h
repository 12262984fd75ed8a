/* api/kinds.h: what each kind's own file gives the kind table (kinds.c): its schema and
 * example texts and its validate/run/csv/cost functions. Private to api/. */
#ifndef API_KINDS_H
#define API_KINDS_H

#include "api_int.h"
#include "params.h"

/* kind_modal.c: modal.axial and modal.torsional (row data: a const eng_field *). */
extern const struct api_param api_modal_bar_params[];
extern const char api_modal_axial_example[];
extern const char api_modal_torsional_example[];
int api_modal_bar_normalise(const api_kind *k, const api_model *model, const json_t *params, json_t **canon,
			    api_error *err);
int api_modal_bar_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
		api_error *err);
int api_modal_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err);
double api_modal_bar_cost(const api_kind *k, const api_model *model, const json_t *canon);

/* kind_whirl.c: whirl.kinematics and whirl.lumped (no model; whirl.lumped may take one). */
extern const struct api_param api_whirl_kin_params[];
extern const char api_whirl_kin_example[];
extern const struct api_param api_whirl_lumped_params[];
extern const char api_whirl_lumped_example[];
int api_whirl_kin_normalise(const api_kind *k, const api_model *model, const json_t *params, json_t **canon,
			    api_error *err);
int api_whirl_kin_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
		api_error *err);
int api_whirl_kin_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err);
double api_whirl_kin_cost(const api_kind *k, const api_model *model, const json_t *canon);
int api_whirl_lumped_normalise(const api_kind *k, const api_model *model, const json_t *params,
			       json_t **canon, api_error *err);
int api_whirl_lumped_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
		api_error *err);
int api_whirl_lumped_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err);
double api_whirl_lumped_cost(const api_kind *k, const api_model *model, const json_t *canon);

/* kind_whirl.c, for both whirl simulations (docs/API-results.md 3): the stored samples for
 * at least 64 per cycle of a motion at fast_hz over duration s (asked when that is more,
 * capped); and clearance_m, hole_radius_m (NAN: null), max_penetration_m and
 * samples_per_whirl_cycle into sim, the contact_too_soft / coarse_orbit warnings into
 * warnings (an array). 0, or -1 on memory failure. */
int api_whirl_points(int asked, double duration, double fast_hz);
struct eng_whirl_simulation;
int api_whirl_sim_checks(json_t *sim, json_t *warnings, const struct eng_whirl_simulation *s, double clearance,
			 double hole_radius);

/* kind_response.c: response.frequency, response.time, shock_absorber, identify.surface. */
extern const struct api_param api_response_frequency_params[];
extern const char api_response_frequency_example[];
extern const struct api_param api_response_time_params[];
extern const char api_response_time_example[];
extern const struct api_param api_shock_params[];
extern const char api_shock_example[];
extern const struct api_param api_identify_surface_params[];
extern const char api_identify_surface_example[];
int api_response_frequency_normalise(const api_kind *k, const api_model *model, const json_t *params,
				     json_t **canon, api_error *err);
int api_response_frequency_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
		api_error *err);
int api_response_frequency_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err);
double api_response_frequency_cost(const api_kind *k, const api_model *model, const json_t *canon);
int api_response_time_normalise(const api_kind *k, const api_model *model, const json_t *params,
				json_t **canon, api_error *err);
int api_response_time_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
		api_error *err);
int api_response_time_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err);
double api_response_time_cost(const api_kind *k, const api_model *model, const json_t *canon);
int api_shock_normalise(const api_kind *k, const api_model *model, const json_t *params, json_t **canon,
			api_error *err);
int api_shock_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
		api_error *err);
int api_shock_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err);
double api_shock_cost(const api_kind *k, const api_model *model, const json_t *canon);
int api_identify_surface_normalise(const api_kind *k, const api_model *model, const json_t *params,
				   json_t **canon, api_error *err);
int api_identify_surface_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
		api_error *err);
int api_identify_surface_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err);
double api_identify_surface_cost(const api_kind *k, const api_model *model, const json_t *canon);

/* kind_identify_whirl.c: identify.whirl (no model; reads an uploaded log). */
extern const struct api_param api_identify_whirl_params[];
extern const char api_identify_whirl_example[];
int api_identify_whirl_normalise(const api_kind *k, const api_model *model, const json_t *params,
				 json_t **canon, api_error *err);
int api_identify_whirl_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
		api_error *err);
int api_identify_whirl_check_upload(const api_kind *k, const json_t *canon, const char *uploads_dir,
				    api_error *err);
int api_identify_whirl_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err);
double api_identify_whirl_cost(const api_kind *k, const api_model *model, const json_t *canon);

/* kind_whirl_fem.c: whirl.fem (the model's BHA as 3D beams with the contact element). */
extern const struct api_param api_whirl_fem_params[];
extern const char api_whirl_fem_example[];
int api_whirl_fem_normalise(const api_kind *k, const api_model *model, const json_t *params,
			    json_t **canon, api_error *err);
int api_whirl_fem_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
		api_error *err);
int api_whirl_fem_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err);
double api_whirl_fem_cost(const api_kind *k, const api_model *model, const json_t *canon);

/* kind_stickslip.c: torsional.stick_slip (the model's string in a surveyed well, API_KIND_WELL). */
extern const struct api_param api_stickslip_params[];
extern const char api_stickslip_example[];
int api_stickslip_normalise(const api_kind *k, const api_model *model, const json_t *params, json_t **canon,
			    api_error *err);
int api_stickslip_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
		      api_error *err);
int api_stickslip_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err);
double api_stickslip_cost(const api_kind *k, const api_model *model, const json_t *canon);

#endif
