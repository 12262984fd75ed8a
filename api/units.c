/* api/units.c: the quantity grammar of DESIGN 5.1 and the unit table with exact factors.
 * Factors come from their definitions (inch 0.0254 m, pound 0.45359237 kg, standard gravity
 * 9.80665 m/s2, US gallon 231 in3) so that derived units are exact to the last bit. */
#include "units.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api_int.h"

#define IN  0.0254		   /* m, exact by definition (1959) */
#define FT  (12.0 * IN)		   /* m */
#define LBM 0.45359237		   /* kg, exact by definition (1959) */
#define GN  9.80665		   /* m/s2, standard gravity (CGPM 1901) */
#define LBF (LBM * GN)		   /* N: 4.4482216152605 exactly */
#define KGF GN			   /* N */
#define GAL (231.0 * IN * IN * IN) /* m3, US gallon: 3.785411784e-3 exactly */
#define PI  3.14159265358979323846

typedef struct {
	const char *name;
	api_dim dim;
	double factor; /* SI value of one unit */
	double offset; /* SI value of the unit's zero (0 for every unit today; a temperature in
			  degC would have 273.15): si = value * factor + offset */
} unit_row;

/* Spellings are matched after normalisation (spaces -> '*', '^' dropped). */
static const unit_row units[] = {
    {"m", API_DIM_LENGTH, 1.0, 0},
    {"mm", API_DIM_LENGTH, 1e-3, 0},
    {"cm", API_DIM_LENGTH, 1e-2, 0},
    {"km", API_DIM_LENGTH, 1e3, 0},
    {"in", API_DIM_LENGTH, IN, 0},
    {"ft", API_DIM_LENGTH, FT, 0},

    {"kg", API_DIM_MASS, 1.0, 0},
    {"g", API_DIM_MASS, 1e-3, 0},
    {"t", API_DIM_MASS, 1e3, 0},
    {"lbm", API_DIM_MASS, LBM, 0},

    {"N", API_DIM_FORCE, 1.0, 0},
    {"kN", API_DIM_FORCE, 1e3, 0},
    {"MN", API_DIM_FORCE, 1e6, 0},
    {"lbf", API_DIM_FORCE, LBF, 0},
    {"klbf", API_DIM_FORCE, 1e3 * LBF, 0},
    {"kgf", API_DIM_FORCE, KGF, 0},
    {"tf", API_DIM_FORCE, 1e3 * KGF, 0},

    {"Pa", API_DIM_PRESSURE, 1.0, 0},
    {"kPa", API_DIM_PRESSURE, 1e3, 0},
    {"MPa", API_DIM_PRESSURE, 1e6, 0},
    {"GPa", API_DIM_PRESSURE, 1e9, 0},
    {"bar", API_DIM_PRESSURE, 1e5, 0},
    {"psi", API_DIM_PRESSURE, LBF / (IN * IN), 0},
    {"ksi", API_DIM_PRESSURE, 1e3 * LBF / (IN * IN), 0},

    {"kg/m3", API_DIM_DENSITY, 1.0, 0},
    {"g/cm3", API_DIM_DENSITY, 1e3, 0},
    {"ppg", API_DIM_DENSITY, LBM / GAL, 0},
    {"lbm/gal", API_DIM_DENSITY, LBM / GAL, 0},
    {"lbm/ft3", API_DIM_DENSITY, LBM / (FT * FT * FT), 0},

    {"N/m", API_DIM_STIFFNESS, 1.0, 0},
    {"kN/m", API_DIM_STIFFNESS, 1e3, 0},
    {"MN/m", API_DIM_STIFFNESS, 1e6, 0},
    {"lbf/in", API_DIM_STIFFNESS, LBF / IN, 0},
    {"lb/in", API_DIM_STIFFNESS, LBF / IN, 0},

    {"N*s/m", API_DIM_DAMPING, 1.0, 0},
    {"Ns/m", API_DIM_DAMPING, 1.0, 0},
    {"kN*s/m", API_DIM_DAMPING, 1e3, 0},
    {"lbf*s/in", API_DIM_DAMPING, LBF / IN, 0},

    {"N*s/m2", API_DIM_DIST_DAMPING, 1.0, 0},
    {"Ns/m2", API_DIM_DIST_DAMPING, 1.0, 0},
    {"lbf*s/ft2", API_DIM_DIST_DAMPING, LBF / (FT * FT), 0},

    {"kg*m2", API_DIM_INERTIA, 1.0, 0},
    {"lbm*ft2", API_DIM_INERTIA, LBM *FT *FT, 0},

    {"N*m/rad", API_DIM_ROT_STIFFNESS, 1.0, 0},
    {"kN*m/rad", API_DIM_ROT_STIFFNESS, 1e3, 0},
    {"lbf*ft/rad", API_DIM_ROT_STIFFNESS, LBF *FT, 0},

    {"N*m*s/rad", API_DIM_ROT_DAMPING, 1.0, 0},
    {"lbf*ft*s/rad", API_DIM_ROT_DAMPING, LBF *FT, 0},

    {"Hz", API_DIM_FREQUENCY, 1.0, 0},
    {"kHz", API_DIM_FREQUENCY, 1e3, 0},
    {"rad/s", API_DIM_FREQUENCY, 1.0 / (2.0 * PI), 0},
    {"rpm", API_DIM_FREQUENCY, 1.0 / 60.0, 0},

    {"s", API_DIM_TIME, 1.0, 0},
    {"ms", API_DIM_TIME, 1e-3, 0},
    {"min", API_DIM_TIME, 60.0, 0},

    {"Pa*s", API_DIM_VISCOSITY, 1.0, 0},
    {"mPa*s", API_DIM_VISCOSITY, 1e-3, 0},
    {"cP", API_DIM_VISCOSITY, 1e-3, 0},

    {"m/s2", API_DIM_ACCELERATION, 1.0, 0},
    {"g", API_DIM_ACCELERATION, GN, 0},

    {"rad", API_DIM_ANGLE, 1.0, 0},
    {"deg", API_DIM_ANGLE, PI / 180.0, 0},

    {"N*m", API_DIM_TORQUE, 1.0, 0},
    {"kN*m", API_DIM_TORQUE, 1e3, 0},
    {"lbf*ft", API_DIM_TORQUE, LBF *FT, 0},
    {"ft*lbf", API_DIM_TORQUE, LBF *FT, 0},

    {"m/s", API_DIM_VELOCITY, 1.0, 0},
    {"ft/s", API_DIM_VELOCITY, FT, 0},
    {"m/h", API_DIM_VELOCITY, 1.0 / 3600.0, 0}, /* rate of penetration */
    {"ft/h", API_DIM_VELOCITY, FT / 3600.0, 0},
};

typedef struct {
	const char *key;	     /* machine name of the dimension (api_units_table) */
	const char *name, *si, *list; /* for messages: "length", "m", "m, mm, cm, km, in, ft" */
} dim_row;

/* Indexed by api_dim; `list` must name every unit of the dimension (test_units checks). */
static const dim_row dims[API_NDIM] = {
    [API_DIM_NONE] = {"none", "dimensionless number", "", "a number without unit"},
    [API_DIM_LENGTH] = {"length", "length", "m", "m, mm, cm, km, in, ft"},
    [API_DIM_MASS] = {"mass", "mass", "kg", "kg, g, t, lbm"},
    [API_DIM_FORCE] = {"force", "force", "N", "N, kN, MN, lbf, klbf, kgf, tf"},
    [API_DIM_PRESSURE] = {"pressure", "pressure or modulus", "Pa", "Pa, kPa, MPa, GPa, bar, psi, ksi"},
    [API_DIM_DENSITY] = {"density", "density", "kg/m3", "kg/m3, g/cm3, ppg, lbm/gal, lbm/ft3"},
    [API_DIM_STIFFNESS] = {"stiffness", "stiffness", "N/m", "N/m, kN/m, MN/m, lbf/in, lb/in"},
    [API_DIM_DAMPING] = {"damping", "viscous damping", "N*s/m", "N*s/m, Ns/m, kN*s/m, lbf*s/in"},
    [API_DIM_DIST_DAMPING] = {"distributed_damping", "distributed damping", "N*s/m2", "N*s/m2, Ns/m2, lbf*s/ft2"},
    [API_DIM_INERTIA] = {"inertia", "mass moment of inertia", "kg*m2", "kg*m2, lbm*ft2"},
    [API_DIM_ROT_STIFFNESS] = {"rotational_stiffness", "rotational stiffness", "N*m/rad", "N*m/rad, kN*m/rad, lbf*ft/rad"},
    [API_DIM_ROT_DAMPING] = {"rotational_damping", "rotational damping", "N*m*s/rad", "N*m*s/rad, lbf*ft*s/rad"},
    [API_DIM_FREQUENCY] = {"frequency", "frequency", "Hz", "Hz, kHz, rad/s, rpm"},
    [API_DIM_TIME] = {"time", "time", "s", "s, ms, min"},
    [API_DIM_VISCOSITY] = {"viscosity", "viscosity", "Pa*s", "Pa*s, mPa*s, cP"},
    [API_DIM_ACCELERATION] = {"acceleration", "acceleration", "m/s2", "m/s2, g"},
    [API_DIM_ANGLE] = {"angle", "angle", "rad", "rad, deg"},
    [API_DIM_TORQUE] = {"torque", "torque", "N*m", "N*m, kN*m, lbf*ft, ft*lbf"},
    [API_DIM_VELOCITY] = {"velocity", "velocity", "m/s", "m/s, ft/s, m/h, ft/h"},
};

const char *api_dim_name(api_dim d)
{
	return (d >= 0 && d < API_NDIM) ? dims[d].name : "?";
}

const char *api_dim_key(api_dim d)
{
	return (d >= 0 && d < API_NDIM) ? dims[d].key : "?";
}

const char *api_dim_si(api_dim d)
{
	return (d >= 0 && d < API_NDIM) ? dims[d].si : "?";
}

const char *api_dim_units(api_dim d)
{
	return (d >= 0 && d < API_NDIM) ? dims[d].list : "?";
}

/* Normalised spelling into out[n]: runs of spaces become '*', '^' is dropped. -1 when the
 * unit does not fit. */
static int unit_normalise(const char *unit, char *out, size_t n)
{
	size_t k = 0;
	for (const char *c = unit; *c; c++) {
		char ch = *c;
		if (ch == '^')
			continue;
		if (ch == ' ') {
			if (k > 0 && out[k - 1] == '*')
				continue;
			ch = '*';
		}
		if (k + 1 >= n)
			return -1;
		out[k++] = ch;
	}
	out[k] = '\0';
	return 0;
}

int api_unit_lookup(const char *unit, api_dim dim, double *factor, api_dim *found)
{
	char norm[API_MAX_QUANTITY_CHARS + 1];
	int other = -1;
	if (unit_normalise(unit, norm, sizeof norm) != 0)
		return -1;
	for (size_t i = 0; i < sizeof units / sizeof units[0]; i++) {
		if (strcmp(units[i].name, norm) != 0)
			continue;
		if (units[i].dim == dim) {
			*factor = units[i].factor;
			return 0;
		}
		if (other < 0)
			other = (int)i;
	}
	if (other < 0)
		return -1;
	if (found)
		*found = units[other].dim;
	return 1;
}

/* Length of the plain decimal number at s (sign, digits, point, exponent), 0 if none. */
static size_t number_span(const char *s)
{
	size_t i = 0, digits = 0;
	if (s[i] == '+' || s[i] == '-')
		i++;
	while (s[i] >= '0' && s[i] <= '9')
		i++, digits++;
	if (s[i] == '.') {
		i++;
		while (s[i] >= '0' && s[i] <= '9')
			i++, digits++;
	}
	if (digits == 0)
		return 0;
	if (s[i] == 'e' || s[i] == 'E') {
		size_t j = i + 1, ed = 0;
		if (s[j] == '+' || s[j] == '-')
			j++;
		while (s[j] >= '0' && s[j] <= '9')
			j++, ed++;
		if (ed > 0)
			i = j; /* else "e" starts the unit? no unit starts with e; leave it to lookup */
	}
	return i;
}

int api_quantity_text(const char *text, api_dim dim, const char *path, double *si, api_error *err)
{
	char num[API_MAX_QUANTITY_CHARS + 1];
	size_t len = strlen(text);
	if (len > API_MAX_QUANTITY_CHARS) {
		api_error_set(err, 422, "invalid_value", path,
			      "%s is longer than %d characters; write \"<number> <unit>\"", path,
			      API_MAX_QUANTITY_CHARS);
		return -1;
	}
	size_t nlen = number_span(text);
	if (nlen == 0) {
		if (dim == API_DIM_NONE)
			api_error_set(err, 422, "invalid_value", path, "%s: \"%s\" is not a finite number",
				      path, text);
		else
			api_error_set(err, 422, "invalid_value", path,
				      "%s: \"%s\" is not a finite number followed by a unit (a %s: "
				      "%s)",
				      path, text, api_dim_name(dim), api_dim_units(dim));
		return -1;
	}
	memcpy(num, text, nlen);
	num[nlen] = '\0';
	char *end = NULL;
	double x = strtod(num, &end);
	const char *unit = text + nlen;
	if (*unit == ' ')
		unit++;
	if (*unit == '\0' && unit != text + nlen) {
		api_error_set(err, 422, "invalid_value", path, "%s: \"%s\" ends with a space", path, text);
		return -1;
	}
	if (*unit == ' ' || (*unit != '\0' && unit[strlen(unit) - 1] == ' ')) {
		api_error_set(err, 422, "invalid_value", path,
			      "%s: \"%s\" has extra spaces; write one space between number and unit", path,
			      text);
		return -1;
	}
	double factor = 1.0;
	if (*unit == '\0') {
		if (dim != API_DIM_NONE) {
			api_error_set(err, 422, "invalid_value", path,
				      "%s: \"%s\" has no unit; a %s takes one of %s (or a bare JSON "
				      "number in %s)",
				      path, text, api_dim_name(dim), api_dim_units(dim), api_dim_si(dim));
			return -1;
		}
	} else {
		api_dim found = API_DIM_NONE;
		int r = (dim == API_DIM_NONE) ? -2 : api_unit_lookup(unit, dim, &factor, &found);
		if (r == -2)
			r = api_unit_lookup(unit, API_NDIM, &factor, &found) == -1 ? -1 : 1;
		if (r == -1) {
			api_error_set(err, 422, "unknown_unit", path,
				      "%s: unknown unit \"%s\"; a %s takes %s", path, unit, api_dim_name(dim),
				      api_dim_units(dim));
			return -1;
		}
		if (r == 1) {
			api_error_set(err, 422, "wrong_dimension", path,
				      "%s: \"%s\" is a %s, but a %s was expected (%s)", path, text,
				      api_dim_name(found), api_dim_name(dim), api_dim_units(dim));
			return -1;
		}
	}
	x *= factor;
	if (!isfinite(x)) {
		api_error_set(err, 422, "invalid_value", path, "%s: \"%s\" is out of range", path, text);
		return -1;
	}
	*si = x;
	return 0;
}

int api_quantity(const json_t *v, api_dim dim, unsigned flags, const char *path, double *si, api_error *err)
{
	double x;
	if (json_is_number(v)) {
		x = json_number_value(v);
	} else if (json_is_string(v)) {
		const char *s = json_string_value(v);
		if ((flags & API_Q_RIGID) && strcmp(s, "rigid") == 0) {
			*si = INFINITY;
			return 0;
		}
		if (strlen(s) != json_string_length(v)) {
			api_error_set(err, 422, "invalid_value", path, "%s contains a NUL byte", path);
			return -1;
		}
		if (api_quantity_text(s, dim, path, &x, err) != 0)
			return -1;
	} else {
		api_error_set(err, 422, "invalid_value", path,
			      "%s must be a %s: a number in %s or a string \"<number> <unit>\"%s", path,
			      (flags & API_Q_RPM) ? "rotation speed" : api_dim_name(dim),
			      (flags & API_Q_RPM) ? "rev/min" : dim == API_DIM_NONE ? "SI" : api_dim_si(dim),
			      (flags & API_Q_RIGID) ? " or \"rigid\"" : "");
		return -1;
	}
	if (!isfinite(x)) {
		api_error_set(err, 422, "invalid_value", path, "%s is not a finite number", path);
		return -1;
	}
	*si = api_round_sig(x);
	return 0;
}

void api_quantity_echo(const json_t *v, api_dim dim, char *buf, size_t n)
{
	if (n == 0)
		return;
	if (json_is_string(v))
		snprintf(buf, n, "%s", json_string_value(v));
	else if (json_is_number(v))
		snprintf(buf, n, "%.12g%s%s", json_number_value(v), dim == API_DIM_NONE ? "" : " ",
			 api_dim_si(dim));
	else
		snprintf(buf, n, "?");
	api_utf8_trim(buf);
}

json_t *api_units_table(void)
{
	json_t *root = json_object(), *ul = json_array(), *dl = json_array();
	int bad = !root || !ul || !dl || json_object_set(root, "units", ul) != 0 ||
		  json_object_set(root, "dimensions", dl) != 0;
	for (size_t i = 0; !bad && i < sizeof units / sizeof units[0]; i++) {
		const unit_row *u = &units[i];
		json_t *row = json_pack("{s:s,s:s,s:f}", "dimension", dims[u->dim].key, "name", u->name,
					"factor", u->factor);
		if (row && u->offset != 0.0 && json_object_set_new(row, "offset", json_real(u->offset)) != 0)
			bad = 1;
		if (!row || json_array_append_new(ul, row) != 0)
			bad = 1;
	}
	for (int d = 0; !bad && d < API_NDIM; d++) {
		json_t *row = json_pack("{s:s,s:s,s:s}", "dimension", dims[d].key, "description",
					dims[d].name, "si", dims[d].si);
		if (!row || json_array_append_new(dl, row) != 0)
			bad = 1;
	}
	json_decref(ul);
	json_decref(dl);
	if (bad) {
		json_decref(root);
		root = NULL;
	}
	return root;
}
