/* engine/whirl_fem.c: whirl of a BHA in a hole by finite elements (thesis sec. 6.4, whirl_fem.h):
 * the beam of fem3d.c, the contact element of contact.c and the HHT-alpha integrator of hht.c. */
#include "whirl_fem.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "contact.h"
#include "fem3d.h"
#include "whirl_regime.h"

#define WF_TOL_DEFAULT	    1e-4
#define WF_SETTLE_DEFAULT   0.25 /* last quarter of the run, as the lumped model */
#define WF_MIN_RADIUS	    1e-9 /* m: a mean orbit radius below it is no whirl */
#define WF_STEPS_PER_PERIOD ENG_WHIRL_FEM_STEPS_PER_PERIOD
#define WF_EPSILON	    1e-3 /* eq. 6.23 regularisation velocity, m/s (the thesis' value) */

/* short names of a node's dofs (fem3d.h) */
enum { UX = ENG_FEM3D_UX, UY = ENG_FEM3D_UY, RX = ENG_FEM3D_RX };

static int pos_ok(double v)
{
	return isfinite(v) && v > 0.0;
}

static int nonneg_ok(double v)
{
	return isfinite(v) && v >= 0.0;
}

typedef struct {
	const eng_band *K, *C; /* the beam's stiffness and damping (borrowed) */
	int n;		       /* its dofs */
	eng_contact c;
	int dof; /* first dof of the contact node */
	double F0, wext;
	double *tmp; /* ndof scratch */
} wf_ctx;

/* f = K q + C v + g_contact(q, v) - F_ext(t) (eq. 6.1, 6.53); tangents into S. */
static int wf_force(void *ctx, double t, const double *q, const double *v, double *f, double ck, double cc,
		    eng_band *S)
{
	wf_ctx *x = ctx;
	int n = x->n, d = x->dof;
	eng_band_mv(x->K, q, f);
	eng_band_mv(x->C, v, x->tmp);
	for (int i = 0; i < n; i++)
		f[i] += x->tmp[i];
	eng_contact_state cs;
	eng_contact_eval(&x->c, q + d, v + d, &cs);
	for (int i = 0; i < 6; i++)
		f[d + i] += cs.g[i];
	f[d + UX] -= x->F0 * cos(x->wext * t);
	f[d + UY] -= x->F0 * sin(x->wext * t);
	if (!S)
		return ENG_OK;
	if (eng_band_axpy(S, ck, x->K) != ENG_OK || eng_band_axpy(S, cc, x->C) != ENG_OK)
		return ENG_EINVAL;
	if (cs.in_contact)
		for (int j = 0; j < 3; j++)
			for (int i = 0; i < 6; i++)
				eng_band_add(S, d + i, d + j, ck * cs.K[i + 6 * j] + cc * cs.C[i + 6 * j]);
	return ENG_OK;
}

typedef struct {
	const wf_ctx *fc;
	int npts, next;
	double dt_out, t_end;
	eng_whirl_fem_result *res;
	eng_whirl_window win; /* the analysis window, fed with every accepted step */
} wf_obs;

/* Cubic Hermite interpolation of dof i between two steps at s in [0, 1]: value and rate. */
static void hermite(const eng_hht_point *p0, const eng_hht_point *p1, int i, double s, double *x, double *xd)
{
	double h = p1->t - p0->t, s2 = s * s, s3 = s2 * s;
	double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
	double d00 = 6 * s2 - 6 * s, d10 = 3 * s2 - 4 * s + 1, d01 = -6 * s2 + 6 * s, d11 = 3 * s2 - 2 * s;
	*x = h00 * p0->q[i] + h10 * h * p0->v[i] + h01 * p1->q[i] + h11 * h * p1->v[i];
	*xd = (d00 * p0->q[i] + d01 * p1->q[i]) / h + d10 * p0->v[i] + d11 * p1->v[i];
}

static int wf_observe(void *ctx, const eng_hht_point *p0, const eng_hht_point *p1)
{
	wf_obs *o = ctx;
	int d = o->fc->dof;
	eng_whirl_simulation *s = &o->res->simulation;
	/* stored samples on the uniform output grid */
	while (o->next < o->npts) {
		double tk = o->next == o->npts - 1 ? o->t_end : o->next * o->dt_out;
		if (tk > p1->t + 1e-12 * o->t_end)
			break;
		double sf = (tk - p0->t) / (p1->t - p0->t), dd[3], vv[3];
		sf = sf < 0 ? 0 : sf > 1 ? 1 : sf;
		for (int k = 0; k < 3; k++)
			hermite(p0, p1, d + k, sf, &dd[k], &vv[k]);
		eng_contact_state cs;
		eng_contact_eval(&o->fc->c, dd, vv, &cs);
		int j = o->next++;
		s->time[j] = tk;
		s->x[j] = dd[0];
		s->y[j] = dd[1];
		o->res->normal_force[j] = cs.normal_force;
		o->res->friction_force[j] = cs.friction_force;
		o->res->force_x[j] = -cs.g[0];
		o->res->force_y[j] = -cs.g[1];
	}
	eng_whirl_window_add_step(&o->win, p0->t, p0->q[d + UX], p0->q[d + UY], p1->t, p1->q[d + UX],
				  p1->q[d + UY]);
	return ENG_OK;
}

int eng_whirl_fem_check(const eng_whirl_fem_params *p)
{
	if (!p || !p->model || eng_model_check(p->model) != ENG_OK)
		return ENG_EINVAL;
	double L = eng_model_length(p->model);
	if (!(isnan(p->contact_at) || (isfinite(p->contact_at) && p->contact_at >= 0 && p->contact_at <= L)))
		return ENG_EINVAL;
	if (!nonneg_ok(p->max_element_length) || !pos_ok(p->rotation_speed) || !pos_ok(p->clearance) ||
	    !pos_ok(p->wall_stiffness) || !nonneg_ok(p->wall_damping) || !nonneg_ok(p->exponent) ||
	    !nonneg_ok(p->friction) || !nonneg_ok(p->axial_friction) || !pos_ok(p->disk_radius) ||
	    !nonneg_ok(p->side_force_amplitude) || !isfinite(p->side_force_frequency) ||
	    !nonneg_ok(p->rayleigh_mass) || !nonneg_ok(p->rayleigh_stiffness) || !pos_ok(p->duration) ||
	    !isfinite(p->hht_alpha) || p->hht_alpha < 0 || p->hht_alpha > 1.0 / 3.0 + 1e-12 ||
	    !nonneg_ok(p->tolerance) || !(p->tolerance < 0.1) || !nonneg_ok(p->settle_fraction) ||
	    !(p->settle_fraction < 1.0) || p->output_points < 0 || p->output_points == 1 ||
	    !nonneg_ok(p->slip_velocity))
		return ENG_EINVAL;
	if (p->output_points > ENG_WHIRL_MAX_SAMPLES)
		return ENG_ERANGE;
	return ENG_OK;
}

void eng_whirl_fem_result_free(eng_whirl_fem_result *r)
{
	if (!r)
		return;
	free(r->simulation.time); /* one block holds every series */
	memset(r, 0, sizeof(*r));
}

/* The largest step: 1/ENG_WHIRL_FEM_STEPS_PER_PERIOD of the shortest period among the
 * rotation, the side force and the first bending mode in contact (Hz). */
static double wf_hmax(const eng_whirl_fem_params *p, double bending_hz_contact)
{
	double fmaxhz = fmax(fmax(p->rotation_speed, fabs(p->side_force_frequency)) / (2 * M_PI), bending_hz_contact);
	return 1.0 / (WF_STEPS_PER_PERIOD * fmaxhz);
}

int eng_whirl_fem_min_steps(const eng_whirl_fem_params *p, double *hmax, double *steps)
{
	int result;
	eng_fem3d *fem = NULL;
	*hmax = NAN;
	*steps = NAN;
	if ((result = eng_whirl_fem_check(p)) != ENG_OK)
		goto out;
	double L = eng_model_length(p->model), zc = isnan(p->contact_at) ? L : p->contact_at, hz;
	eng_fem3d_opts fo = {p->max_element_length, 1, &zc, p->rayleigh_mass, p->rayleigh_stiffness,
			     p->rotation_speed};
	int nf;
	if ((result = eng_fem3d_alloc(p->model, &fo, &fem)) != ENG_OK ||
	    (result = eng_fem3d_bending_frequencies(fem, eng_fem3d_node_at(fem, zc), p->wall_stiffness, 1, &hz,
						    &nf)) != ENG_OK)
		goto out;
	*hmax = wf_hmax(p, hz);
	*steps = p->duration / *hmax;
out:
	eng_fem3d_free(fem);
	return result;
}

/* The contact element of the run at the contact node (eq. 6.10-6.30 with p's wall). */
static int wf_contact(const eng_whirl_fem_params *p, eng_contact *c)
{
	memset(c, 0, sizeof(*c));
	c->n[2] = 1.0;
	c->clearance = p->clearance;
	c->stiffness = p->wall_stiffness;
	c->exponent = p->exponent > 0 ? p->exponent : 1.0;
	c->damping = p->wall_damping;
	c->friction = p->friction;
	c->axial_friction = p->axial_friction;
	c->disk_radius = p->disk_radius;
	c->rotation_speed = p->rotation_speed;
	c->epsilon = p->slip_velocity > 0 ? p->slip_velocity : WF_EPSILON;
	return eng_contact_check(c);
}

/* The stored series of r: npts samples of seven quantities in one block (freed through
 * simulation.time). ENG_OK or ENG_ENOMEM. */
static int wf_outputs_alloc(eng_whirl_fem_result *r, int npts)
{
	double *block = malloc(sizeof(double) * 7 * (size_t)npts);
	if (!block)
		return ENG_ENOMEM;
	eng_whirl_simulation *s = &r->simulation;
	s->nsamples = npts;
	s->time = block;
	s->x = block + npts;
	s->y = block + 2 * (size_t)npts;
	r->normal_force = block + 3 * (size_t)npts;
	r->friction_force = block + 4 * (size_t)npts;
	r->force_x = block + 5 * (size_t)npts;
	r->force_y = block + 6 * (size_t)npts;
	return ENG_OK;
}

/* The integrator's options; atol (ndof values) gets the absolute tolerances: translations
 * against the clearance scale, rotations against it over the shortest element. */
static eng_hht_opts wf_hht_opts(const eng_whirl_fem_params *p, const eng_fem3d *fem, double bending_hz_contact,
				double *atol)
{
	double tol = p->tolerance > 0 ? p->tolerance : WF_TOL_DEFAULT;
	double scale = fmax(p->clearance, 1e-4), lmin = eng_model_length(p->model);
	int nn = eng_fem3d_nnodes(fem), n = eng_fem3d_ndof(fem);
	for (int e = 0; e + 1 < nn; e++)
		lmin = fmin(lmin, eng_fem3d_node_z(fem, e + 1) - eng_fem3d_node_z(fem, e));
	for (int i = 0; i < n; i++)
		atol[i] = tol * scale * (i % ENG_FEM3D_DOF >= RX ? 1.0 / lmin : 1.0);
	eng_hht_opts o = eng_hht_opts_default();
	o.alpha = p->hht_alpha;
	o.hmax = wf_hmax(p, bending_hz_contact);
	o.h0 = 0.1 * o.hmax;
	o.rtol = tol;
	o.atol_v = atol;
	o.max_newton = ENG_WHIRL_FEM_MAX_NEWTON;
	o.max_steps = ENG_WHIRL_FEM_MAX_STEPS;
	return o;
}

/* The observer of the run: output grid and analysis window (the last settle_fraction). */
static void wf_obs_init(wf_obs *ob, const eng_whirl_fem_params *p, const wf_ctx *fc, int npts,
			eng_whirl_fem_result *r)
{
	memset(ob, 0, sizeof(*ob));
	ob->fc = fc;
	ob->npts = npts;
	ob->dt_out = p->duration / (npts - 1);
	ob->t_end = p->duration;
	ob->res = r;
	double settle = p->settle_fraction > 0 ? p->settle_fraction : WF_SETTLE_DEFAULT;
	eng_whirl_window_init(&ob->win, p->duration * (1.0 - settle), p->duration, p->clearance);
	r->simulation.window_start = ob->win.t_start;
}

int eng_whirl_fem_run(const eng_whirl_fem_params *p, const eng_control *ctl, eng_whirl_fem_result *out)
{
	int result;
	eng_fem3d *fem = NULL;
	eng_hht_work *w = NULL;
	double *q = NULL, *v = NULL, *atol = NULL, *tmp = NULL;
	eng_whirl_fem_result r;
	memset(&r, 0, sizeof(r));
	memset(out, 0, sizeof(*out));
	if ((result = eng_whirl_fem_check(p)) != ENG_OK)
		goto out;
	double L = eng_model_length(p->model), zc = isnan(p->contact_at) ? L : p->contact_at;
	eng_fem3d_opts fo = {p->max_element_length, 1, &zc, p->rayleigh_mass, p->rayleigh_stiffness,
			     p->rotation_speed};
	if ((result = eng_fem3d_alloc(p->model, &fo, &fem)) != ENG_OK)
		goto out;
	int n = eng_fem3d_ndof(fem), cn = eng_fem3d_node_at(fem, zc);
	r.contact_node = cn;
	r.contact_z = eng_fem3d_node_z(fem, cn);
	r.nnodes = eng_fem3d_nnodes(fem);
	int nf;
	if ((result = eng_fem3d_bending_frequencies(fem, -1, 0.0, 1, &r.bending_hz_free, &nf)) != ENG_OK ||
	    (result = eng_fem3d_bending_frequencies(fem, cn, p->wall_stiffness, 1, &r.bending_hz_contact,
						    &nf)) != ENG_OK)
		goto out;
	wf_ctx fc = {0};
	fc.K = eng_fem3d_stiffness(fem);
	fc.C = eng_fem3d_damping(fem);
	fc.n = n;
	fc.dof = ENG_FEM3D_DOF * cn;
	fc.F0 = p->side_force_amplitude;
	fc.wext = p->side_force_frequency;
	if ((result = wf_contact(p, &fc.c)) != ENG_OK)
		goto out;
	int npts = p->output_points ? p->output_points : ENG_WHIRL_FEM_DEFAULT_POINTS;
	q = calloc((size_t)n, sizeof(double));
	v = calloc((size_t)n, sizeof(double));
	atol = malloc(sizeof(double) * (size_t)n);
	tmp = malloc(sizeof(double) * (size_t)n);
	w = eng_hht_work_alloc(n, ENG_FEM3D_BAND, ENG_FEM3D_BAND);
	if (!q || !v || !atol || !tmp || !w || wf_outputs_alloc(&r, npts) != ENG_OK) {
		result = ENG_ENOMEM;
		goto out;
	}
	fc.tmp = tmp;
	eng_hht_opts o = wf_hht_opts(p, fem, r.bending_hz_contact, atol);
	if (p->duration / o.hmax > (double)ENG_WHIRL_FEM_MAX_STEPS) {
		result = ENG_ERANGE;
		goto out;
	}
	wf_obs ob;
	wf_obs_init(&ob, p, &fc, npts, &r);
	eng_whirl_simulation *s = &r.simulation;
	result = eng_hht_run(wf_force, &fc, eng_fem3d_mass(fem), eng_fem3d_fixed(fem), 0.0, p->duration, q, v,
			     NULL, &o, w, wf_observe, &ob, ctl, &r.hht);
	s->ode.naccept = r.hht.naccept;
	s->ode.nreject = r.hht.nreject;
	s->ode.nfev = r.hht.nfev;
	s->ode.hlast = r.hht.hlast;
	s->ode.t_reached = r.hht.t_reached;
	if (result != ENG_OK)
		goto out;
	s->nsamples = ob.next;
	eng_whirl_window_classify(&ob.win, p->rotation_speed, WF_MIN_RADIUS, s);
	*out = r;
	memset(&r, 0, sizeof(r));
out:
	eng_whirl_fem_result_free(&r);
	eng_fem3d_free(fem);
	eng_hht_work_free(w);
	free(q);
	free(v);
	free(atol);
	free(tmp);
	return result;
}
