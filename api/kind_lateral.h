/* api/kind_lateral.h: what kind_lateral.c gives the kind table (kinds.c): modal.lateral,
 * campbell.lateral and buckling (thesis ch. 4). Private to api/. */
#ifndef API_KIND_LATERAL_H
#define API_KIND_LATERAL_H

#include "api_int.h"
#include "params.h"

extern const struct api_param api_modal_lateral_params[];
extern const char api_modal_lateral_example[];
int api_modal_lateral_normalise(const api_kind *k, const api_model *model, const json_t *params,
				json_t **canon, api_error *err);
int api_modal_lateral_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
			  api_error *err);
int api_modal_lateral_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err);
double api_modal_lateral_cost(const api_kind *k, const api_model *model, const json_t *canon);

extern const struct api_param api_campbell_lateral_params[];
extern const char api_campbell_lateral_example[];
int api_campbell_lateral_normalise(const api_kind *k, const api_model *model, const json_t *params,
				   json_t **canon, api_error *err);
int api_campbell_lateral_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
			     api_error *err);
int api_campbell_lateral_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err);
double api_campbell_lateral_cost(const api_kind *k, const api_model *model, const json_t *canon);

extern const struct api_param api_buckling_params[];
extern const char api_buckling_example[];
int api_buckling_normalise(const api_kind *k, const api_model *model, const json_t *params, json_t **canon,
			   api_error *err);
int api_buckling_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
		     api_error *err);
int api_buckling_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err);
double api_buckling_cost(const api_kind *k, const api_model *model, const json_t *canon);

#endif
