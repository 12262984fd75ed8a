/* engine/eng.c: statuses, job control and model utilities shared by every analysis. */
#include "eng.h"

#include <math.h>
#include <stdlib.h>
#include <time.h>

static const char *const eng_messages[ENG_NSTATUS] = {
	[ENG_OK] = "success",
	[ENG_EINVAL] = "invalid argument or model",
	[ENG_ENOMEM] = "out of memory",
	[ENG_ESING] = "singular matrix at this frequency or load",
	[ENG_EMAXITER] = "iteration did not converge within its limit",
	[ENG_ECANCEL] = "cancelled",
	[ENG_ETIME] = "time limit exceeded",
	[ENG_ELAPACK] = "LAPACK failure",
	[ENG_ERANGE] = "request exceeds what the engine supports",
	[ENG_EUNSUPPORTED] = "the model asks for something this analysis cannot honour",
};

const char *eng_strerror(int status)
{
	if (status < 0 || status >= ENG_NSTATUS || !eng_messages[status])
		return "unknown engine status";
	return eng_messages[status];
}

double eng_now(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int eng_control_check(const eng_control *ctl)
{
	if (!ctl)
		return ENG_OK;
	if (ctl->cancel && *ctl->cancel)
		return ENG_ECANCEL;
	if (ctl->deadline > 0 && eng_now() > ctl->deadline)
		return ENG_ETIME;
	return ENG_OK;
}

void eng_control_progress(const eng_control *ctl, double fraction)
{
	if (ctl && ctl->progress)
		ctl->progress(ctl->progress_ctx, fraction < 0 ? 0 : fraction > 1 ? 1 : fraction);
}

double eng_model_length(const eng_model *m)
{
	double L = 0;
	for (int i = 0; i < m->nsections; i++)
		L += m->sections[i].length;
	return L;
}

int eng_model_section_at(const eng_model *m, double x)
{
	double s = 0;
	for (int i = 0; i < m->nsections; i++) {
		s += m->sections[i].length;
		if (x <= s)
			return i;
	}
	return -1;
}

static int material_ok(const eng_material *mt)
{
	return isfinite(mt->youngs_modulus) && mt->youngs_modulus > 0 && isfinite(mt->shear_modulus) &&
	       mt->shear_modulus > 0 && isfinite(mt->density) && mt->density > 0 &&
	       isfinite(mt->poisson_ratio) && mt->poisson_ratio >= 0 && mt->poisson_ratio < 0.5 &&
	       isfinite(mt->shear_coefficient) && mt->shear_coefficient > 0;
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return (x > y) - (x < y);
}

int eng_model_positions(const eng_model *m, const double *a, int na, const double *b, int nb,
			double **pos, int *n)
{
	*pos = NULL;
	*n = 0;
	if (na < 0 || nb < 0 || (na && !a) || (nb && !b))
		return ENG_EINVAL;
	const double L = eng_model_length(m), tol = 1e-9 * fmax(1.0, L);
	double *p = malloc(sizeof(double) * (size_t)(2 + m->nsections + m->ncomponents + na + nb));
	if (!p)
		return ENG_ENOMEM;
	int np = 0;
	p[np++] = 0;
	double s = 0;
	for (int i = 0; i < m->nsections; i++) {
		s += m->sections[i].length;
		p[np++] = s;
	}
	for (int i = 0; i < m->ncomponents; i++)
		p[np++] = m->components[i].at;
	for (int i = 0; i < na + nb; i++) {
		double x = i < na ? a[i] : b[i - na];
		if (!isfinite(x) || x < -tol || x > L + tol) {
			free(p);
			return ENG_EINVAL;
		}
		p[np++] = fmin(fmax(x, 0), L);
	}
	qsort(p, (size_t)np, sizeof(double), cmp_double);
	int nu = 0;
	for (int i = 0; i < np; i++)
		if (nu == 0 || p[i] - p[nu - 1] > tol)
			p[nu++] = p[i];
	p[nu - 1] = L; /* the bit sits exactly at the end */
	*pos = p;
	*n = nu;
	return ENG_OK;
}

int eng_model_check(const eng_model *m)
{
	if (!m || m->nsections < 1 || !m->sections || m->ncomponents < 0 ||
	    (m->ncomponents > 0 && !m->components))
		return ENG_EINVAL;
	for (int i = 0; i < m->nsections; i++) {
		const eng_section *s = &m->sections[i];
		if (!isfinite(s->length) || s->length <= 0 || !isfinite(s->outer_diameter) ||
		    !isfinite(s->inner_diameter) || s->inner_diameter < 0 ||
		    s->inner_diameter >= s->outer_diameter || !material_ok(&s->material))
			return ENG_EINVAL;
	}
	double L = eng_model_length(m);
	for (int i = 0; i < m->ncomponents; i++) {
		const eng_component *c = &m->components[i];
		if (!isfinite(c->at) || c->at < 0 || c->at > L * (1 + 1e-12))
			return ENG_EINVAL;
		if (isnan(c->stiffness) || c->stiffness < 0 || !isfinite(c->damping) || c->damping < 0 ||
		    !isfinite(c->mass) || c->mass < 0 || !isfinite(c->inertia) || c->inertia < 0 ||
		    isnan(c->torsional_stiffness) || c->torsional_stiffness < 0 ||
		    !isfinite(c->torsional_damping) || c->torsional_damping < 0)
			return ENG_EINVAL;
	}
	return ENG_OK;
}

void eng_modal_result_free(eng_modal_result *r)
{
	if (!r)
		return;
	for (int i = 0; i < r->nmodes; i++) {
		free(r->modes[i].at_m);
		free(r->modes[i].value);
	}
	free(r->modes);
	free(r);
}
