/* engine/eng.h: the public core of the drilldyn numerical engine: status codes, the
 * drillstring model shared by every analysis (DESIGN 5.2, in SI units), job control.
 *
 * The engine is a plain C library (libc, LAPACKE, BLAS, FFTW3): no HTTP, JSON or SQLite.
 * Conventions: SI units; positions measured down the string from its top; functions that
 * can fail return an eng_status; functions that allocate end in _alloc and have a _free;
 * no hidden global state, so distinct calls may run in distinct threads. */
#ifndef ENG_H
#define ENG_H

#include <complex.h>
#include <stddef.h>

#define ENG_VERSION "0.1.0"

/* Standard gravity, m/s2 (CGPM 1901): the one value of g in the engine, the one api/units.c
 * converts kgf and g with. */
#define ENG_STANDARD_GRAVITY 9.80665

typedef double complex eng_cplx;

/* One status enum for the engine; ENG_OK is 0. */
typedef enum {
	ENG_OK = 0,
	ENG_EINVAL,   /* an argument is out of its domain (a length <= 0, a NaN, ...) */
	ENG_ENOMEM,   /* an allocation failed */
	ENG_ESING,    /* a matrix that must be regular is singular at this parameter */
	ENG_EMAXITER, /* an iteration did not converge within its cap */
	ENG_ECANCEL,  /* the caller's cancel flag was raised */
	ENG_ETIME,    /* the caller's deadline passed */
	ENG_ELAPACK,  /* LAPACK reported an illegal argument or failure */
	ENG_ERANGE,   /* the request exceeds what the engine supports (too many modes...) */
	ENG_EUNSUPPORTED, /* the model asks for something this analysis cannot honour */
	ENG_NSTATUS
} eng_status;

/* A sentence for a status; never NULL; static storage. */
const char *eng_strerror(int status);

/* ---- Job control: cancel flag, deadline, progress ---------------------------------- */
typedef struct {
	const volatile int *cancel; /* when non-NULL and *cancel != 0: stop with ENG_ECANCEL */
	double deadline;            /* CLOCK_MONOTONIC seconds; 0 means none: past it ENG_ETIME */
	void (*progress)(void *ctx, double fraction); /* optional, fraction in [0, 1] */
	void *progress_ctx;
} eng_control;

/* ENG_OK, ENG_ECANCEL or ENG_ETIME. ctl may be NULL. Thread-safe. */
int eng_control_check(const eng_control *ctl);
/* Reports progress when a callback is set. ctl may be NULL. */
void eng_control_progress(const eng_control *ctl, double fraction);
/* CLOCK_MONOTONIC now, in seconds. */
double eng_now(void);

/* ---- The drillstring model (DESIGN 5.2), all values SI ----------------------------- */
typedef struct {
	double youngs_modulus;    /* Pa */
	double shear_modulus;     /* Pa */
	double density;           /* kg/m3 */
	double poisson_ratio;     /* - */
	double shear_coefficient; /* Timoshenko shear coefficient, - */
} eng_material;

typedef struct {
	char name[64];
	double length;         /* m, > 0 */
	double outer_diameter; /* m, > inner_diameter */
	double inner_diameter; /* m, >= 0 */
	eng_material material; /* the section's own, or the model's */
} eng_section;

typedef enum {
	ENG_COMP_STABILIZER,
	ENG_COMP_SHOCK_SUB,
	ENG_COMP_MASS,
	ENG_COMP_SENSOR
} eng_component_type;

typedef struct {
	eng_component_type type;
	char name[64];
	double at;                  /* m from the top of the string */
	double stiffness;           /* stabilizer: lateral N/m (INFINITY: rigid); shock sub: axial N/m */
	double damping;             /* stabilizer: lateral N s/m; shock sub: axial N s/m */
	double torsional_stiffness; /* shock sub: N m/rad (INFINITY: torsionally rigid, the default) */
	double torsional_damping;   /* shock sub: N m s/rad */
	double mass;                /* mass component: kg */
	double inertia;             /* mass component: polar inertia kg m2 */
} eng_component;

/* An axial or torsional end: a lumped mass (inertia) on a spring-damper to ground
 * (Fig. 3.1: hook, travelling block), or fixed. All zero and fixed == 0 is a free end. */
typedef struct {
	int fixed;        /* the end does not move */
	double mass;      /* kg (torsional: polar inertia kg m2) */
	double stiffness; /* N/m to ground (torsional N m/rad) */
	double damping;   /* N s/m to ground (torsional N m s/rad) */
} eng_end1;

typedef enum {
	ENG_LAT_FREE,
	ENG_LAT_CLAMPED,
	ENG_LAT_PINNED,
	ENG_LAT_GUIDED, /* rotation fixed, displacement free */
	ENG_LAT_SPRING  /* lateral_stiffness and rotational_stiffness */
} eng_lateral_bc;

typedef struct {
	eng_lateral_bc kind;
	double lateral_stiffness;    /* N/m (ENG_LAT_SPRING) */
	double rotational_stiffness; /* N m/rad (ENG_LAT_SPRING, top only) */
} eng_end_lateral;

typedef struct {
	eng_end1 axial, torsional;
	eng_end_lateral lateral;
} eng_top;

typedef struct {
	double mass;    /* kg, lumped at the bit in every field */
	double inertia; /* polar inertia kg m2 at the bit (torsional) */
	eng_end1 axial, torsional;
	eng_end_lateral lateral;
} eng_bit;

typedef struct {
	int present;
	double density;                /* kg/m3 */
	double viscosity;              /* Pa s */
	double added_mass_coefficient; /* eq. 4.12, - */
} eng_mud;

typedef enum { ENG_DAMP_NONE, ENG_DAMP_VISCOUS, ENG_DAMP_SQUIRE_WHITEHOUSE } eng_damping_model;

typedef struct {
	eng_damping_model model;
	double coefficient; /* viscous: N s/m2, force per unit length per unit velocity (DESIGN 3.1) */
	double k_gamma;     /* Squire-Whitehouse radiation coefficient, eq. 3.4, in [0, 3] */
} eng_damping;

typedef struct {
	int present;
	double ratio;  /* eq. 4.17 ratio, - (0 when radius is used) */
	double radius; /* m (0 when ratio is used) */
} eng_curvature;

/* The model: plain data. Arrays are borrowed by every engine call that takes a model. */
typedef struct {
	int nsections;
	const eng_section *sections; /* top to bit */
	int ncomponents;
	const eng_component *components;
	eng_top top;
	eng_bit bit;
	eng_mud mud;
	eng_damping damping;
	eng_curvature curvature;
} eng_model;

/* Total length of the string (m). */
double eng_model_length(const eng_model *m);
/* Index of the section containing position x (the upper one at a junction), or -1. */
int eng_model_section_at(const eng_model *m, double x);
/* The node positions every chain builder starts from, ascending and merged within
 * 1e-9 max(1, L): the top, every section junction, every component, the positions a[0..na)
 * and b[0..nb) (either may be NULL when its count is 0), and the bit at exactly L.
 * *pos: new array (caller frees), *n its length. Errors: ENG_EINVAL (a position off the
 * string or not finite), ENG_ENOMEM. */
int eng_model_positions(const eng_model *m, const double *a, int na, const double *b, int nb,
			double **pos, int *n);

/* ENG_OK when lengths, diameters and materials are finite and physical and components lie
 * on the string; otherwise ENG_EINVAL. Validation of user input belongs to api/; this is
 * the engine's own guard. */
int eng_model_check(const eng_model *m);

typedef enum { ENG_FIELD_AXIAL, ENG_FIELD_TORSIONAL, ENG_FIELD_LATERAL } eng_field;

/* ---- Modal results (shared by the axial, torsional and lateral analyses) ------------ */
typedef struct {
	int index;             /* 1-based */
	double frequency_hz;
	double modal_mass;     /* eq. 2.14a for the shape normalised to max |value| = 1 */
	double modal_stiffness; /* eq. 2.14c: omega^2 modal_mass */
	int npoints;
	double *at_m;  /* npoints positions from the top */
	double *value; /* npoints displacements (axial m, torsional rad, lateral m) */
} eng_mode;

typedef struct {
	int nmodes;
	eng_mode *modes;
	double max_frequency_hz; /* the upper end of the searched band */
	int count_below_max;     /* Wittrick-Williams count of natural frequencies below it */
	int truncated;           /* more modes exist below max_frequency_hz than were asked for */
} eng_modal_result;

void eng_modal_result_free(eng_modal_result *r);

#endif
