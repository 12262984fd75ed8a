/* engine/surface.c: the bit seen from a sensor (sec. 3.2.6, eq. 3.9-3.11): the bit force and
 * displacement (axial) or torque and angle (torsional) time histories from the force and
 * motion measured at a sensor, through the exact 2x2 dynamic stiffness of the string between
 * the sensor and the bit. Only the part below the sensor enters: the rig's uncertain
 * suspension (hook, travelling block) does not. */
#include "response.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bar.h"
#include "fft.h"

void eng_surface_result_free(eng_surface_result *r)
{
	if (!r)
		return;
	free(r->time_s);
	free(r->bit_force);
	free(r->bit_displacement);
	free(r);
}

int eng_surface_bar_chain_alloc(const eng_model *m, eng_field field, double sensor_at, eng_chain **out)
{
	int st = ENG_OK;
	eng_section *secs = NULL;
	eng_component *comps = NULL;
	if (!out)
		return ENG_EINVAL;
	*out = NULL;
	if (!m || (field != ENG_FIELD_AXIAL && field != ENG_FIELD_TORSIONAL) || !isfinite(sensor_at))
		return ENG_EINVAL;
	if ((st = eng_model_check(m)))
		return st;
	double L = eng_model_length(m), tol = 1e-9 * fmax(1.0, L);
	if (sensor_at < -tol || sensor_at > L - tol)
		return ENG_EINVAL; /* the sensor must have string below it */
	secs = calloc((size_t)m->nsections, sizeof *secs);
	comps = calloc((size_t)(m->ncomponents ? m->ncomponents : 1), sizeof *comps);
	if (!secs || !comps) {
		st = ENG_ENOMEM;
		goto out;
	}
	/* the sections below the sensor, the first one cut at the sensor */
	int ns = 0;
	double top = 0;
	for (int i = 0; i < m->nsections; i++) {
		double bot = top + m->sections[i].length;
		if (bot > sensor_at + tol) {
			secs[ns] = m->sections[i];
			secs[ns].length = bot - fmax(top, sensor_at);
			ns++;
		}
		top = bot;
	}
	/* the components strictly below the sensor, shifted; what sits at the sensor belongs to
	 * the part above (the sensor reads the string just below itself) */
	int nc = 0;
	for (int i = 0; i < m->ncomponents; i++)
		if (m->components[i].at > sensor_at + tol) {
			comps[nc] = m->components[i];
			comps[nc].at -= sensor_at;
			nc++;
		}
	eng_model sub = *m;
	sub.nsections = ns;
	sub.sections = secs;
	sub.ncomponents = nc;
	sub.components = comps;
	memset(&sub.top, 0, sizeof sub.top); /* free at the sensor: D_g is the substructure's own */
	sub.top.lateral.kind = ENG_LAT_FREE;
	double at0 = 0;
	int node = -1;
	if ((st = eng_bar_chain_alloc(&sub, field, &at0, 1, NULL, 0, out, &node)))
		goto out;
	if (node != 0 || eng_chain_order(*out) != 2) {
		eng_chain_free(*out);
		*out = NULL;
		st = ENG_EINVAL; /* a fixed bit leaves nothing to identify */
	}
out:
	free(secs);
	free(comps);
	return st;
}

int eng_surface_identify(eng_chain *below, eng_field field, const eng_surface_signals *in,
			 const eng_control *ctl, eng_surface_result **out)
{
	int st = ENG_OK;
	double *buf = NULL;
	eng_cplx *Xm = NULL, *Fm = NULL;
	eng_surface_result *r = NULL;
	if (!out)
		return ENG_EINVAL;
	*out = NULL;
	if (!below || !in || in->n < 2 || !isfinite(in->dt) || in->dt <= 0 || !in->force || !in->motion ||
	    (in->motion_kind != ENG_QTY_DISPLACEMENT && in->motion_kind != ENG_QTY_VELOCITY &&
	     in->motion_kind != ENG_QTY_ACCELERATION) ||
	    (field != ENG_FIELD_AXIAL && field != ENG_FIELD_TORSIONAL) || eng_chain_order(below) != 2)
		return ENG_EINVAL;
	int ks = eng_rsp_master_index(below, (eng_rsp_point){0, 0});
	int kb = eng_rsp_master_index(below, (eng_rsp_point){eng_chain_nnodes(below) - 1, 0});
	if (ks < 0 || kb < 0)
		return ENG_EINVAL;
	int n = in->n;
	size_t N = eng_fft_good_size(2 * (size_t)n), nc = N / 2 + 1;
	buf = calloc(N, sizeof(double));
	Xm = malloc(sizeof(eng_cplx) * nc);
	Fm = malloc(sizeof(eng_cplx) * nc);
	r = calloc(1, sizeof *r);
	if (!buf || !Xm || !Fm || !r) {
		st = ENG_ENOMEM;
		goto out;
	}
	r->n = n;
	r->time_s = malloc(sizeof(double) * (size_t)n);
	r->bit_force = malloc(sizeof(double) * (size_t)n);
	r->bit_displacement = malloc(sizeof(double) * (size_t)n);
	if (!r->time_s || !r->bit_force || !r->bit_displacement) {
		st = ENG_ENOMEM;
		goto out;
	}
	/* the force the part above applies on the substructure at the sensor: minus the tension
	 * (axial), plus the transmitted torque (torsional); zero-padded to 2n */
	double sg = field == ENG_FIELD_AXIAL ? -1.0 : 1.0;
	for (int i = 0; i < n; i++) {
		if (!isfinite(in->force[i]) || !isfinite(in->motion[i])) {
			st = ENG_EINVAL;
			goto out;
		}
		buf[i] = sg * in->force[i];
	}
	if ((st = eng_fft_r2c(N, buf, Fm)))
		goto out;
	if ((st = eng_rsp_displacement_from(in->motion_kind, n, in->dt, in->motion, buf)))
		goto out;
	if ((st = eng_fft_r2c(N, buf, Xm)))
		goto out;
	eng_cplx D[4];
	for (size_t j = 0; j < nc; j++) {
		if ((j & 255) == 0 && (st = eng_control_check(ctl)))
			goto out;
		double w = 2 * M_PI * (double)j / ((double)N * in->dt);
		if ((st = eng_chain_restrained(below, w, 0, D, NULL)))
			goto out;
		eng_cplx dss = D[ks + 2 * ks], dsb = D[ks + 2 * kb], dbs = D[kb + 2 * ks],
			 dbb = D[kb + 2 * kb];
		if (dsb == 0 || !isfinite(creal(dsb)) || !isfinite(cimag(dsb))) {
			st = ENG_ESING;
			goto out;
		}
		eng_cplx xm = Xm[j];
		/* eq. 3.9 rearranged into eq. 3.10: X_b = A X_m + B F_m, F_b = C X_m + D F_m with
		 * A = -D_ss/D_sb, B = 1/D_sb, C = D_bs + D_bb A, D = D_bb/D_sb */
		eng_cplx A = -dss / dsb, B = 1.0 / dsb;
		eng_cplx xb = A * xm + B * Fm[j];
		Fm[j] = dbs * xm + dbb * xb;
		Xm[j] = xb;
	}
	/* eq. 3.11 */
	if ((st = eng_fft_c2r(N, Xm, buf)))
		goto out;
	memcpy(r->bit_displacement, buf, sizeof(double) * (size_t)n);
	if ((st = eng_fft_c2r(N, Fm, buf)))
		goto out;
	memcpy(r->bit_force, buf, sizeof(double) * (size_t)n);
	for (int i = 0; i < n; i++)
		r->time_s[i] = i * in->dt;
	r->nfft = N;
	r->df_hz = 1.0 / ((double)N * in->dt);
	*out = r;
	r = NULL;
out:
	free(buf);
	free(Xm);
	free(Fm);
	eng_surface_result_free(r);
	return st;
}
