/* api/units.h: physical quantities in requests (DESIGN 5.1): a JSON number in SI units or a
 * string "<number> <unit>", converted to SI with exact factors; dimension checked. */
#ifndef API_UNITS_H
#define API_UNITS_H

#include <jansson.h>

#include "api.h"

/* The dimensions a request field may have. The SI unit of each is what a bare JSON number
 * means; for frequency that is Hz (cycles per second), for angle rad. */
typedef enum {
	API_DIM_NONE,	       /* dimensionless: a number, no unit */
	API_DIM_LENGTH,	       /* m */
	API_DIM_MASS,	       /* kg */
	API_DIM_FORCE,	       /* N */
	API_DIM_PRESSURE,      /* Pa (pressure, moduli) */
	API_DIM_DENSITY,       /* kg/m3 */
	API_DIM_STIFFNESS,     /* N/m */
	API_DIM_DAMPING,       /* N*s/m (viscous damper) */
	API_DIM_DIST_DAMPING,  /* N*s/m2 (distributed, per unit length, DESIGN 3.1) */
	API_DIM_INERTIA,       /* kg*m2 */
	API_DIM_ROT_STIFFNESS, /* N*m/rad */
	API_DIM_ROT_DAMPING,   /* N*m*s/rad */
	API_DIM_FREQUENCY,     /* Hz */
	API_DIM_TIME,	       /* s */
	API_DIM_VISCOSITY,     /* Pa*s */
	API_DIM_ACCELERATION,  /* m/s2 */
	API_DIM_ANGLE,	       /* rad */
	API_DIM_TORQUE,	       /* N*m */
	API_DIM_VELOCITY,      /* m/s */
	API_NDIM
} api_dim;

/* "length", "mass"...; static string. */
const char *api_dim_name(api_dim d);
/* Machine name of the dimension ("length", "rotational_stiffness"), as api_units_table
 * and the params' JSON Schema ("x-dimension") give it; static string. */
const char *api_dim_key(api_dim d);
/* The SI unit a bare number means ("m", "Hz", "" for dimensionless); static string. */
const char *api_dim_si(api_dim d);

/* Looks a unit up. The spelling is normalised first: internal spaces mean '*' ("N s/m"),
 * '^' before an exponent is dropped ("kg*m^2"). Returns 0 and *factor (SI value of one
 * unit) when unit has dimension dim; 1 and *found when it exists with another dimension;
 * -1 when unknown. */
int api_unit_lookup(const char *unit, api_dim dim, double *factor, api_dim *found);

/* Parses quantity text "<number>[ ]<unit>" (one optional space) of dimension dim into SI.
 * The number is a plain decimal (sign, digits, point, exponent: "1e7", "-2.5E-3"); nan,
 * inf and hex are refused. A dimensionless quantity is a number with no unit.
 * Errors, all 422 with path: "unknown_unit", "wrong_dimension" (the message says what was
 * expected), "invalid_value" (not a number, no unit, not finite). */
int api_quantity_text(const char *text, api_dim dim, const char *path, double *si, api_error *err);

enum {
	API_Q_RIGID = 1u << 0, /* the string "rigid" is allowed and means +INFINITY */
	API_Q_RPM = 1u << 1    /* a rotation speed whose bare number is rev/min (messages say so) */
};

/* A JSON quantity: a number in SI, or a string as above (flags: API_Q_RIGID). The result is
 * finite (or +INFINITY for "rigid") and rounded to canonical digits. 0, or -1 with 422. */
int api_quantity(const json_t *v, api_dim dim, unsigned flags, const char *path, double *si, api_error *err);

/* How the user wrote a quantity, for messages: the string itself, or the number with its SI
 * unit ("0.1524 m"). Writes at most n bytes into buf (NUL-terminated). */
void api_quantity_echo(const json_t *v, api_dim dim, char *buf, size_t n);

/* The units accepted for dim, ", "-separated ("m, mm, cm, km, in, ft"); static string. */
const char *api_dim_units(api_dim d);

#endif
