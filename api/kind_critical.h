/* api/kind_critical.h: the critical-speed map shared by the critical_speeds kind and
 * campbell.lateral (kind_critical.c; docs/API-results.md sections 1-2). Private to api/. */
#ifndef API_KIND_CRITICAL_H
#define API_KIND_CRITICAL_H

#include "api_int.h"
#include "params.h"

/* The critical speeds of one WOB into obj (a JSON object, borrowed): "buckled",
 * "critical_speeds", "avoid_bands", "safe_windows", "first_critical_rpm",
 * "widest_safe_window" (docs/API-results.md 1). rpm range [from, to] sampled at `samples`
 * rpm, orders[0..norders), margin a fraction of the critical rpm, axial_load an
 * eng_axial_load. *buckled (may be NULL) says the BHA is buckled under the WOB.
 * 0, or -1 with err (engine errors named for kind). Thread-safe. */
int api_critical_wob_json(const char *kind, const api_model *model, double wob, int axial_load, double from,
			  double to, int samples, const int *orders, int norders, double margin,
			  const eng_control *ctl, json_t *obj, int *buckled, api_error *err);

/* Estimated seconds of api_critical_wob_json for one WOB (cost functions). */
double api_critical_cost_wob(const api_model *model, int distributed, int points, int norders);

/* The excitation orders: the row params.orders of critical_speeds and campbell.lateral
 * (an array of 1..API_CRIT_MAX_ORDERS integers; null: [1], mass imbalance) and its item row;
 * after the read api_critical_orders_canon makes canon["orders"] the sorted unique list. */
extern const struct api_param api_critical_order_item[];
#define API_CRIT_ORDERS_ROW                                                                             \
	{"orders", API_P_LIST, API_DIM_NONE, API_P_NULL_DEFAULT, 1, API_CRIT_MAX_ORDERS, 0, NULL,       \
	 api_critical_order_item, API_P_NOWHERE,                                                         \
	 "excitation orders: 1 mass imbalance, n an n-blade bit, 3 a roller cone's axial excitation; "   \
	 "null: [1]"}
int api_critical_orders_canon(json_t *canon, api_error *err);

/* The orders of a canonical "orders" array into out (at most API_CRIT_MAX_ORDERS); count. */
int api_critical_orders(const json_t *canon, int *out);

#define API_CRIT_MAX_ORDERS 10 /* excitation orders per job: 1x, blades, 3x and a few more */
#define API_CRIT_MAX_ORDER  20 /* a 20-blade PDC bit is the most bladed in use */
#define API_CRIT_MAX_WOBS   20 /* WOBs of one map: each is a Campbell sweep */

/* kind_critical.c: the critical_speeds kind. */
extern const struct api_param api_critical_params[];
extern const char api_critical_example[];
int api_critical_normalise(const api_kind *k, const api_model *model, const json_t *params, json_t **canon,
			   api_error *err);
int api_critical_run(const api_kind *k, const api_run_ctx *ctx, const json_t *canon, json_t **result,
		     api_error *err);
int api_critical_csv(const api_kind *k, const json_t *result, api_buf *b, api_error *err);
double api_critical_cost(const api_kind *k, const api_model *model, const json_t *canon);

#endif
