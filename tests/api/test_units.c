/* tests/api/test_units.c: the quantity grammar and unit table of api/units.c: every unit
 * against its definition, exactness of the defined factors, bad spellings, wrong
 * dimensions, non-finite values. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "api_int.h"
#include "check.h"
#include "units.h"

/* Independent definitions (NIST SP 811): inch and foot, pound, standard gravity, gallon. */
#define T_IN  0.0254
#define T_LBM 0.45359237
#define T_G   9.80665
#define T_LBF (T_LBM * T_G)
#define T_GAL (231 * T_IN * T_IN * T_IN)

typedef struct {
	const char *unit;
	api_dim dim;
	double factor;
} row;

static const row rows[] = {
    {"m", API_DIM_LENGTH, 1},
    {"mm", API_DIM_LENGTH, 1e-3},
    {"cm", API_DIM_LENGTH, 1e-2},
    {"km", API_DIM_LENGTH, 1e3},
    {"in", API_DIM_LENGTH, 0.0254},
    {"ft", API_DIM_LENGTH, 0.3048},
    {"kg", API_DIM_MASS, 1},
    {"g", API_DIM_MASS, 1e-3},
    {"t", API_DIM_MASS, 1000},
    {"lbm", API_DIM_MASS, 0.45359237},
    {"N", API_DIM_FORCE, 1},
    {"kN", API_DIM_FORCE, 1e3},
    {"MN", API_DIM_FORCE, 1e6},
    {"lbf", API_DIM_FORCE, 4.4482216152605},
    {"klbf", API_DIM_FORCE, 4448.2216152605},
    {"kgf", API_DIM_FORCE, 9.80665},
    {"tf", API_DIM_FORCE, 9806.65},
    {"Pa", API_DIM_PRESSURE, 1},
    {"kPa", API_DIM_PRESSURE, 1e3},
    {"MPa", API_DIM_PRESSURE, 1e6},
    {"GPa", API_DIM_PRESSURE, 1e9},
    {"bar", API_DIM_PRESSURE, 1e5},
    {"psi", API_DIM_PRESSURE, 6894.757293168361},
    {"ksi", API_DIM_PRESSURE, 6894757.293168361},
    {"kg/m3", API_DIM_DENSITY, 1},
    {"g/cm3", API_DIM_DENSITY, 1000},
    {"ppg", API_DIM_DENSITY, 119.82642731689663},
    {"lbm/gal", API_DIM_DENSITY, T_LBM / T_GAL},
    {"lbm/ft3", API_DIM_DENSITY, 16.018463373960138},
    {"N/m", API_DIM_STIFFNESS, 1},
    {"kN/m", API_DIM_STIFFNESS, 1e3},
    {"MN/m", API_DIM_STIFFNESS, 1e6},
    {"lbf/in", API_DIM_STIFFNESS, 175.12683524647636},
    {"lb/in", API_DIM_STIFFNESS, 175.12683524647636},
    {"N*s/m", API_DIM_DAMPING, 1},
    {"N s/m", API_DIM_DAMPING, 1},
    {"Ns/m", API_DIM_DAMPING, 1},
    {"kN*s/m", API_DIM_DAMPING, 1e3},
    {"lbf*s/in", API_DIM_DAMPING, T_LBF / T_IN},
    {"N*s/m2", API_DIM_DIST_DAMPING, 1},
    {"N s/m2", API_DIM_DIST_DAMPING, 1},
    {"Ns/m2", API_DIM_DIST_DAMPING, 1},
    {"N*s/m^2", API_DIM_DIST_DAMPING, 1},
    {"kg*m2", API_DIM_INERTIA, 1},
    {"kg m2", API_DIM_INERTIA, 1},
    {"kg*m^2", API_DIM_INERTIA, 1},
    {"lbm*ft2", API_DIM_INERTIA, T_LBM * 0.3048 * 0.3048},
    {"N*m/rad", API_DIM_ROT_STIFFNESS, 1},
    {"kN*m/rad", API_DIM_ROT_STIFFNESS, 1e3},
    {"lbf*ft/rad", API_DIM_ROT_STIFFNESS, T_LBF * 0.3048},
    {"N*m*s/rad", API_DIM_ROT_DAMPING, 1},
    {"N m s/rad", API_DIM_ROT_DAMPING, 1},
    {"lbf*ft*s/rad", API_DIM_ROT_DAMPING, T_LBF * 0.3048},
    {"Hz", API_DIM_FREQUENCY, 1},
    {"kHz", API_DIM_FREQUENCY, 1e3},
    {"rad/s", API_DIM_FREQUENCY, 0.15915494309189535},
    {"rpm", API_DIM_FREQUENCY, 1.0 / 60},
    {"s", API_DIM_TIME, 1},
    {"ms", API_DIM_TIME, 1e-3},
    {"min", API_DIM_TIME, 60},
    {"Pa*s", API_DIM_VISCOSITY, 1},
    {"mPa*s", API_DIM_VISCOSITY, 1e-3},
    {"cP", API_DIM_VISCOSITY, 1e-3},
    {"m/s2", API_DIM_ACCELERATION, 1},
    {"m/s^2", API_DIM_ACCELERATION, 1},
    {"g", API_DIM_ACCELERATION, 9.80665},
    {"rad", API_DIM_ANGLE, 1},
    {"deg", API_DIM_ANGLE, 0.017453292519943295},
    {"N*m", API_DIM_TORQUE, 1},
    {"kN*m", API_DIM_TORQUE, 1e3},
    {"lbf*ft", API_DIM_TORQUE, 1.3558179483314004},
    {"ft*lbf", API_DIM_TORQUE, 1.3558179483314004},
    {"m/s", API_DIM_VELOCITY, 1},
    {"ft/s", API_DIM_VELOCITY, 0.3048},
};

/* Parses text as dim; NAN on error (error in *e). */
static double q(const char *text, api_dim dim, api_error *e)
{
	double x = NAN;
	memset(e, 0, sizeof *e);
	if (api_quantity_text(text, dim, "model.x", &x, e) != 0)
		return NAN;
	return x;
}

static void expect_error(const char *text, api_dim dim, const char *code)
{
	api_error e;
	double x = q(text, dim, &e);
	CHECK(isnan(x) && e.http_status == 422 && strcmp(e.code, code) == 0 && strcmp(e.path, "model.x") == 0,
	      "\"%s\" as %s: 422 %s with path (got %d %s \"%s\")", text, api_dim_name(dim), code,
	      e.http_status, e.code, e.message);
}

int main(void)
{
	api_error e;
	char text[96];

	/* every unit: one unit and a high-entropy multiple; factors from the definitions
	 * above or their decimal expansions to 17 digits. A derived factor is a product of up
	 * to 4 rounded doubles computed in another order than here, so each side carries up to
	 * 4 half-ulp roundings: rel 1e-15 (about 4.5 ulp) bounds their difference. */
	for (size_t i = 0; i < sizeof rows / sizeof rows[0]; i++) {
		snprintf(text, sizeof text, "1 %s", rows[i].unit);
		CHECK_REL(q(text, rows[i].dim, &e), rows[i].factor, 1e-15, text);
		snprintf(text, sizeof text, "2.385 %s", rows[i].unit);
		CHECK_REL(q(text, rows[i].dim, &e), 2.385 * rows[i].factor, 1.2e-15, text);
	}
	/* the defined factors are exact */
	CHECK(q("1 in", API_DIM_LENGTH, &e) == 0.0254, "1 in is exactly 0.0254 m");
	CHECK(q("1 ft", API_DIM_LENGTH, &e) == 12 * 0.0254, "1 ft is exactly 12 in");
	CHECK(q("1 kgf", API_DIM_FORCE, &e) == 9.80665, "1 kgf is exactly 9.80665 N");
	CHECK_REL(q("1 lbf", API_DIM_FORCE, &e), 4.4482216152605, 2.3e-16, "lbf = 4.4482216152605 N");
	CHECK_REL(q("1 psi", API_DIM_PRESSURE, &e), 6894.757293168, 1e-13, "psi = 6894.757293168 Pa");
	CHECK_REL(q("1 ppg", API_DIM_DENSITY, &e), 119.826427, 3e-9, "ppg = 119.826427 kg/m3 (9 digits)");
	CHECK_REL(q("80000 lbf/in", API_DIM_STIFFNESS, &e), 80000 * T_LBF / T_IN, 2.3e-16, "80000 lbf/in");
	CHECK_REL(q("120 rpm", API_DIM_FREQUENCY, &e), 2.0, 2.3e-16, "120 rpm is 2 Hz");
	CHECK_REL(q("6.283185307179586 rad/s", API_DIM_FREQUENCY, &e), 1.0, 4e-16, "2 pi rad/s is 1 Hz");

	/* spellings: with and without space, exponents, signs */
	CHECK(q("12in", API_DIM_LENGTH, &e) == q("12 in", API_DIM_LENGTH, &e), "12in == 12 in");
	CHECK(q("1e7 N/m", API_DIM_STIFFNESS, &e) == 1e7, "1e7 N/m");
	CHECK(q("1E+7N/m", API_DIM_STIFFNESS, &e) == 1e7, "1E+7N/m");
	CHECK(q("-2.5e-3 m", API_DIM_LENGTH, &e) == -2.5e-3, "-2.5e-3 m parses (ranges are the model's)");
	CHECK(q(".5 m", API_DIM_LENGTH, &e) == 0.5, ".5 m");
	CHECK(q("0.3", API_DIM_NONE, &e) == 0.3, "\"0.3\" is a dimensionless number");
	CHECK(q("500 g", API_DIM_MASS, &e) == 0.5, "g is a gram where a mass is expected");
	CHECK(q("2 g", API_DIM_ACCELERATION, &e) == 2 * 9.80665,
	      "g is standard gravity where an acceleration is expected");

	/* 12 in and 304.8 mm: the same canonical number */
	{
		json_t *a = json_string("12 in"), *b = json_string("304.8 mm"), *c = json_real(0.3048);
		double xa = 0, xb = 1, xc = 2;
		api_quantity(a, API_DIM_LENGTH, 0, "a", &xa, &e);
		api_quantity(b, API_DIM_LENGTH, 0, "b", &xb, &e);
		api_quantity(c, API_DIM_LENGTH, 0, "c", &xc, &e);
		CHECK(xa == xb && xb == xc,
		      "\"12 in\", \"304.8 mm\" and 0.3048 give one number (%.17g %.17g %.17g)", xa, xb, xc);
		json_decref(a);
		json_decref(b);
		json_decref(c);
	}

	/* bad text */
	expect_error("12  in", API_DIM_LENGTH, "invalid_value");
	expect_error(" 12 in", API_DIM_LENGTH, "invalid_value");
	expect_error("12 in ", API_DIM_LENGTH, "invalid_value");
	expect_error("12 ", API_DIM_LENGTH, "invalid_value");
	expect_error("12", API_DIM_LENGTH, "invalid_value");
	expect_error("", API_DIM_LENGTH, "invalid_value");
	expect_error("in", API_DIM_LENGTH, "invalid_value");
	expect_error("nan m", API_DIM_LENGTH, "invalid_value");
	expect_error("NaN", API_DIM_NONE, "invalid_value");
	expect_error("inf m", API_DIM_LENGTH, "invalid_value");
	expect_error("-infinity N", API_DIM_FORCE, "invalid_value");
	expect_error("1e999 m", API_DIM_LENGTH, "invalid_value");
	expect_error("1e308 km", API_DIM_LENGTH, "invalid_value");
	expect_error("0x10 m", API_DIM_LENGTH, "unknown_unit");
	expect_error("12 furlong", API_DIM_LENGTH, "unknown_unit");
	expect_error("12 M", API_DIM_LENGTH, "unknown_unit");
	expect_error("12 IN", API_DIM_LENGTH, "unknown_unit");
	expect_error("12 lb", API_DIM_MASS, "unknown_unit");
	expect_error("12 in/s", API_DIM_LENGTH, "unknown_unit");
	expect_error("0.3 m", API_DIM_NONE, "wrong_dimension");
	expect_error("12 kg", API_DIM_LENGTH, "wrong_dimension");
	expect_error("1e7 N", API_DIM_STIFFNESS, "wrong_dimension");
	expect_error("800 N*s/m", API_DIM_DIST_DAMPING, "wrong_dimension");
	expect_error("800 N*s/m2", API_DIM_DAMPING, "wrong_dimension");
	expect_error("120 rpm", API_DIM_TIME, "wrong_dimension");
	expect_error("2 g", API_DIM_LENGTH, "wrong_dimension");
	{
		q("12 kg", API_DIM_LENGTH, &e);
		CHECK(strstr(e.message, "mass") && strstr(e.message, "length") &&
			  strstr(e.message, "model.x"),
		      "wrong dimension says what it is and what was expected: %s", e.message);
		q("12 furlong", API_DIM_LENGTH, &e);
		CHECK(strstr(e.message, "furlong") && strstr(e.message, "ft"),
		      "unknown unit names it and lists the accepted ones: %s", e.message);
	}
	{
		char longtext[200];
		memset(longtext, '1', sizeof longtext - 3);
		memcpy(longtext + sizeof longtext - 3, " m", 3);
		expect_error(longtext, API_DIM_LENGTH, "invalid_value");
	}

	/* JSON values */
	{
		json_t *t = json_true(), *r = json_string("rigid"), *n = json_integer(7);
		double x = 0;
		CHECK(api_quantity(t, API_DIM_LENGTH, 0, "p", &x, &e) != 0 && e.http_status == 422,
		      "true is not a quantity");
		CHECK(api_quantity(r, API_DIM_STIFFNESS, API_Q_RIGID, "p", &x, &e) == 0 && isinf(x) && x > 0,
		      "\"rigid\" is +inf where allowed");
		CHECK(api_quantity(r, API_DIM_STIFFNESS, 0, "p", &x, &e) != 0 &&
			  strcmp(e.code, "invalid_value") == 0,
		      "\"rigid\" refused where not allowed");
		CHECK(api_quantity(n, API_DIM_MASS, 0, "p", &x, &e) == 0 && x == 7.0,
		      "an integer is a number in SI");
		json_decref(t);
		json_decref(r);
		json_decref(n);
	}

	/* every unit a dimension lists is accepted for that dimension */
	for (int d = API_DIM_LENGTH; d < API_NDIM; d++) {
		char list[256];
		int bad = 0, count = 0;
		snprintf(list, sizeof list, "%s", api_dim_units((api_dim)d));
		for (char *tok = strtok(list, ", "); tok; tok = strtok(NULL, ", ")) {
			double f;
			count++;
			if (api_unit_lookup(tok, (api_dim)d, &f, NULL) != 0)
				bad++;
		}
		CHECK(count > 0 && bad == 0, "the %d units listed for %s are all accepted", count,
		      api_dim_name((api_dim)d));
	}
	/* api_units_table: every unit the grammar accepts, with the factor the grammar uses;
	 * each row's quantity "1 <name>" reads back as factor, and the names of each dimension
	 * are exactly the list its messages give (api_dim_units). */
	{
		json_t *t = api_units_table();
		json_t *ul = json_object_get(t, "units"), *dl = json_object_get(t, "dimensions"), *u;
		size_t i;
		int bad = 0, nunits = 0;
		CHECK(json_is_array(ul) && json_is_array(dl) && json_array_size(dl) == API_NDIM,
		      "api_units_table: units and %d dimensions", API_NDIM);
		json_array_foreach(ul, i, u)
		{
			const char *name = json_string_value(json_object_get(u, "name"));
			const char *dk = json_string_value(json_object_get(u, "dimension"));
			double f = json_number_value(json_object_get(u, "factor")), si = NAN;
			int d = -1;
			for (int k = 0; k < API_NDIM; k++)
				if (dk && strcmp(api_dim_key((api_dim)k), dk) == 0)
					d = k;
			char utext[96];
			snprintf(utext, sizeof utext, "1 %s", name ? name : "?");
			api_error ue;
			if (d < 0 || !name || api_quantity_text(utext, (api_dim)d, "u", &si, &ue) != 0 ||
			    si != f || json_object_get(u, "offset")) {
				bad++;
				printf("# unit row %zu (%s %s): read %.17g, table %.17g\n", i, name, dk, si, f);
			}
			/* the name is in its dimension's list of the messages */
			const char *list = d >= 0 ? api_dim_units((api_dim)d) : "";
			size_t nl = name ? strlen(name) : 0;
			const char *at = name ? strstr(list, name) : NULL;
			while (at && !((at == list || at[-1] == ' ') && (at[nl] == ',' || at[nl] == '\0')))
				at = strstr(at + 1, name);
			if (!at) {
				bad++;
				printf("# unit %s missing from the list \"%s\"\n", name, list);
			}
			nunits++;
		}
		CHECK(bad == 0 && nunits > 60, "api_units_table: %d units, each read back with its factor "
		      "by the quantity grammar, each in its dimension's list", nunits);
		/* a few factors against their definitions */
		int found = 0;
		json_array_foreach(ul, i, u)
		{
			const char *name = json_string_value(json_object_get(u, "name"));
			double f = json_number_value(json_object_get(u, "factor"));
			if (strcmp(name, "lbf") == 0)
				found += f == 0.45359237 * 9.80665;
			if (strcmp(name, "ft") == 0)
				found += f == 12 * 0.0254;
			if (strcmp(name, "rpm") == 0)
				found += f == 1.0 / 60.0;
		}
		CHECK(found == 3, "api_units_table: lbf, ft, rpm from their definitions");
		size_t nd = 0;
		json_array_foreach(dl, i, u)
			nd += json_is_string(json_object_get(u, "si")) && json_is_string(json_object_get(u, "description"));
		CHECK(nd == API_NDIM, "api_units_table: every dimension names its SI unit");
		json_decref(t);
	}
	return check_done();
}
