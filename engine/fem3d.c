/* engine/fem3d.c: the finite element BHA of thesis chapter 6: 3D Timoshenko beam elements with
 * consistent mass, assembly into band matrices (band.c), banded eigenfrequencies (fem3d.h). */
#include "fem3d.h"

#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ==== The beam model ================================================================ */

struct eng_fem3d {
	int nnodes, ndof;
	double *z; /* node positions, m from the top */
	eng_band M, K, C;
	unsigned char *fixed;
};

/* short names of a node's dofs (fem3d.h) */
enum { UX = ENG_FEM3D_UX, UY = ENG_FEM3D_UY, UZ = ENG_FEM3D_UZ, RX = ENG_FEM3D_RX, RY = ENG_FEM3D_RY, RZ = ENG_FEM3D_RZ };

/* Section properties of one element. */
typedef struct {
	double E, G, rho, kappa;
	double A, Ib, Jp; /* area, bending second moment, polar moment */
	double mlat;	  /* lateral mass per length incl. mud added mass, kg/m */
	double clat;	  /* distributed lateral viscous damping, N s/m2 */
} fem_sec;

/* Five-point Gauss-Legendre on [0, 1]: exact for the degree-6 integrands of the mass. */
static const double GX[5] = {0.046910077030668, 0.230765344947158, 0.5, 0.769234655052842, 0.953089922969332};
static const double GW[5] = {0.118463442528095, 0.239314335249683, 0.284444444444444, 0.239314335249683,
			     0.118463442528095};

/* Interdependent interpolation of a Timoshenko element (Friedman & Kosmatka 1993) over
 * (v1, t1, v2, t2) with t = dv/dz in the bending-free limit: displacement Nv and section
 * rotation Nt at xi in [0, 1]; phi = 12 EI / (kappa G A L^2). The shear strain v' - t is
 * constant on the element and the static solution is exact. */
static void tim_shape(double xi, double L, double phi, double Nv[4], double Nt[4])
{
	double d = 1.0 + phi, x2 = xi * xi, x3 = x2 * xi;
	Nv[0] = (2 * x3 - 3 * x2 - phi * xi + 1 + phi) / d;
	Nv[1] = L * (x3 - (2 + phi / 2) * x2 + (1 + phi / 2) * xi) / d;
	Nv[2] = -(2 * x3 - 3 * x2 - phi * xi) / d;
	Nv[3] = L * (x3 - (1 - phi / 2) * x2 - (phi / 2) * xi) / d;
	Nt[0] = 6 * (x2 - xi) / (d * L);
	Nt[1] = (3 * x2 - (4 + phi) * xi + 1 + phi) / d;
	Nt[2] = -6 * (x2 - xi) / (d * L);
	Nt[3] = (3 * x2 - (2 - phi) * xi) / d;
}

/* Bending in one plane over (v1, t1, v2, t2): stiffness (exact Timoshenko), consistent
 * translational and rotary mass, and the shape integrals int Nv^T Nv (for the distributed
 * damping) and int Nt^T Nt (gyroscopic moments). 4 x 4 column-major. */
static void tim_plane(const fem_sec *s, double L, double K[16], double Mm[16], double Nvv[16], double Ntt[16])
{
	double EI = s->E * s->Ib, phi = 12.0 * EI / (s->kappa * s->G * s->A * L * L);
	double c = EI / ((1 + phi) * L * L * L), L2 = L * L;
	double k[16] = {12,  6 * L,  -12, 6 * L,  6 * L, (4 + phi) * L2, -6 * L, (2 - phi) * L2,
			-12, -6 * L, 12,  -6 * L, 6 * L, (2 - phi) * L2, -6 * L, (4 + phi) * L2};
	for (int i = 0; i < 16; i++) {
		K[i] = c * k[i];
		Mm[i] = 0.0;
		Nvv[i] = 0.0;
		Ntt[i] = 0.0;
	}
	for (int g = 0; g < 5; g++) {
		double Nv[4], Nt[4];
		tim_shape(GX[g], L, phi, Nv, Nt);
		double w = GW[g] * L;
		for (int i = 0; i < 4; i++)
			for (int j = 0; j < 4; j++) {
				Nvv[i + 4 * j] += w * Nv[i] * Nv[j];
				Ntt[i + 4 * j] += w * Nt[i] * Nt[j];
				Mm[i + 4 * j] +=
				    w * (s->mlat * Nv[i] * Nv[j] + s->rho * s->Ib * Nt[i] * Nt[j]);
			}
	}
}

/* Adds the 12 x 12 matrices of the element between nodes a and a + 1. */
static int add_element(eng_fem3d *f, int a, const fem_sec *s, double L, double spin)
{
	int result = ENG_OK;
	double K[16], Mm[16], Nvv[16], Ntt[16];
	tim_plane(s, L, K, Mm, Nvv, Ntt);
	int b0 = ENG_FEM3D_DOF * a, b1 = b0 + ENG_FEM3D_DOF;
	/* xz plane: (ux, ry) with ry = dux/dz; yz plane: (uy, rx) with rx = -duy/dz */
	int px[4] = {b0 + UX, b0 + RY, b1 + UX, b1 + RY}, py[4] = {b0 + UY, b0 + RX, b1 + UY, b1 + RX};
	double sx[4] = {1, 1, 1, 1}, sy[4] = {1, -1, 1, -1};
	for (int i = 0; i < 4; i++)
		for (int j = 0; j < 4; j++) {
			int ij = i + 4 * j;
			double gx = sx[i] * sx[j], gy = sy[i] * sy[j];
			result |= eng_band_add(&f->K, px[i], px[j], gx * K[ij]);
			result |= eng_band_add(&f->K, py[i], py[j], gy * K[ij]);
			result |= eng_band_add(&f->M, px[i], px[j], gx * Mm[ij]);
			result |= eng_band_add(&f->M, py[i], py[j], gy * Mm[ij]);
			/* gyroscopic: theta_y = Nt (ux, ry) and theta_x = Nt (-uy, rx); the x moment
			 * row gets + 2 rho I spin theta_y', the y row - 2 rho I spin theta_x' */
			if (spin != 0.0) {
				double g = 2.0 * s->rho * s->Ib * spin * Ntt[ij];
				double cy_i = i % 2 ? 1.0 : -1.0, cy_j = j % 2 ? 1.0 : -1.0;
				result |= eng_band_add(&f->C, py[i], px[j], cy_i * g);
				result |= eng_band_add(&f->C, px[i], py[j], -cy_j * g);
			}
			if (s->clat > 0.0) {
				result |= eng_band_add(&f->C, px[i], px[j], gx * s->clat * Nvv[ij]);
				result |= eng_band_add(&f->C, py[i], py[j], gy * s->clat * Nvv[ij]);
			}
		}
	/* axial bar and torsion: linear interpolation, consistent mass */
	double ka = s->E * s->A / L, ma = s->rho * s->A * L / 6.0;
	double kt = s->G * s->Jp / L, mt = s->rho * s->Jp * L / 6.0;
	int ia[2] = {b0 + UZ, b1 + UZ}, it[2] = {b0 + RZ, b1 + RZ};
	for (int i = 0; i < 2; i++)
		for (int j = 0; j < 2; j++) {
			double sk = i == j ? 1.0 : -1.0, sm = i == j ? 2.0 : 1.0;
			result |= eng_band_add(&f->K, ia[i], ia[j], sk * ka);
			result |= eng_band_add(&f->M, ia[i], ia[j], sm * ma);
			result |= eng_band_add(&f->K, it[i], it[j], sk * kt);
			result |= eng_band_add(&f->M, it[i], it[j], sm * mt);
		}
	return result ? ENG_ERANGE : ENG_OK;
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;
	return x < y ? -1 : x > y;
}

static int nonneg_ok(double v)
{
	return isfinite(v) && v >= 0.0;
}

/* The node positions: breakpoints sorted and merged, each span split evenly. */
static int make_mesh(const eng_model *m, const eng_fem3d_opts *o, double hmax, double **zout, int *nout)
{
	int result = ENG_OK;
	double L = eng_model_length(m), *bp = NULL, *z = NULL;
	int nbp = 0, cap = m->nsections + m->ncomponents + (o ? o->nextra : 0) + 2;
	bp = malloc(sizeof(double) * (size_t)cap);
	if (!bp) {
		result = ENG_ENOMEM;
		goto out;
	}
	bp[nbp++] = 0.0;
	double s = 0.0;
	for (int i = 0; i < m->nsections; i++) {
		s += m->sections[i].length;
		bp[nbp++] = s;
	}
	for (int i = 0; i < m->ncomponents; i++)
		if (m->components[i].type != ENG_COMP_SENSOR)
			bp[nbp++] = m->components[i].at;
	for (int i = 0; o && i < o->nextra; i++) {
		if (!isfinite(o->extra_nodes[i]) || o->extra_nodes[i] < 0 || o->extra_nodes[i] > L) {
			result = ENG_EINVAL;
			goto out;
		}
		bp[nbp++] = o->extra_nodes[i];
	}
	qsort(bp, (size_t)nbp, sizeof(double), cmp_double);
	double tol = 1e-9 * L;
	int k = 0;
	for (int i = 0; i < nbp; i++)
		if (k == 0 || bp[i] - bp[k - 1] > tol)
			bp[k++] = bp[i];
	bp[k - 1] = L; /* the last breakpoint is the bit */
	nbp = k;
	long nn = 1;
	for (int i = 1; i < nbp; i++) {
		double span = bp[i] - bp[i - 1];
		double ne = ceil(span / hmax - 1e-9);
		if (ne > ENG_FEM3D_MAX_NODES) {
			result = ENG_ERANGE;
			goto out;
		}
		nn += ne < 1 ? 1 : (long)ne;
	}
	if (nn > ENG_FEM3D_MAX_NODES) {
		result = ENG_ERANGE;
		goto out;
	}
	z = malloc(sizeof(double) * (size_t)nn);
	if (!z) {
		result = ENG_ENOMEM;
		goto out;
	}
	int n = 0;
	z[n++] = 0.0;
	for (int i = 1; i < nbp; i++) {
		double span = bp[i] - bp[i - 1];
		int ne = (int)ceil(span / hmax - 1e-9);
		if (ne < 1)
			ne = 1;
		for (int e = 1; e < ne; e++)
			z[n++] = bp[i - 1] + span * e / ne;
		z[n++] = bp[i];
	}
	*zout = z;
	*nout = n;
	z = NULL;
out:
	free(bp);
	free(z);
	return result;
}

static void section_props(const eng_model *m, const eng_section *sec, fem_sec *s)
{
	double ro = 0.5 * sec->outer_diameter, ri = 0.5 * sec->inner_diameter;
	s->E = sec->material.youngs_modulus;
	s->G = sec->material.shear_modulus;
	s->rho = sec->material.density;
	s->kappa = sec->material.shear_coefficient;
	s->A = M_PI * (ro * ro - ri * ri);
	s->Ib = M_PI / 4.0 * (ro * ro * ro * ro - ri * ri * ri * ri);
	s->Jp = 2.0 * s->Ib;
	s->mlat = s->rho * s->A;
	if (m->mud.present) /* eq. 4.12: added mass of the displaced mud */
		s->mlat += m->mud.added_mass_coefficient * m->mud.density * M_PI * ro * ro;
	s->clat = m->damping.model == ENG_DAMP_VISCOUS ? m->damping.coefficient : 0.0;
}

/* Holds or springs a lateral end at node i. */
static int apply_lateral(eng_fem3d *f, int i, const eng_end_lateral *e, int top)
{
	int d = ENG_FEM3D_DOF * i, r = ENG_OK;
	switch (e->kind) {
	case ENG_LAT_FREE:
		break;
	case ENG_LAT_CLAMPED:
		f->fixed[d + RX] = f->fixed[d + RY] = 1;
		f->fixed[d + UX] = f->fixed[d + UY] = 1;
		break;
	case ENG_LAT_PINNED:
		f->fixed[d + UX] = f->fixed[d + UY] = 1;
		break;
	case ENG_LAT_GUIDED:
		f->fixed[d + RX] = f->fixed[d + RY] = 1;
		break;
	case ENG_LAT_SPRING:
		if (!nonneg_ok(e->lateral_stiffness) || (top && !nonneg_ok(e->rotational_stiffness)))
			return ENG_EINVAL;
		r |= eng_band_add(&f->K, d + UX, d + UX, e->lateral_stiffness);
		r |= eng_band_add(&f->K, d + UY, d + UY, e->lateral_stiffness);
		if (top) {
			r |= eng_band_add(&f->K, d + RX, d + RX, e->rotational_stiffness);
			r |= eng_band_add(&f->K, d + RY, d + RY, e->rotational_stiffness);
		}
		break;
	default:
		return ENG_EINVAL;
	}
	return r ? ENG_ERANGE : ENG_OK;
}

int eng_fem3d_alloc(const eng_model *m, const eng_fem3d_opts *o, eng_fem3d **out)
{
	int result = ENG_OK;
	eng_fem3d *f = NULL;
	*out = NULL;
	if (!m || eng_model_check(m) != ENG_OK) {
		result = ENG_EINVAL;
		goto out;
	}
	double hmax = o && o->max_element_length > 0 ? o->max_element_length : ENG_FEM3D_DEFAULT_ELEMENT;
	double ra = o ? o->rayleigh_mass : 0.0, rb = o ? o->rayleigh_stiffness : 0.0;
	if (o && !isfinite(o->spin)) {
		result = ENG_EINVAL;
		goto out;
	}
	if (!isfinite(hmax) ||
	    (o && (o->max_element_length < 0 || o->nextra < 0 || (o->nextra > 0 && !o->extra_nodes))) ||
	    !nonneg_ok(ra) || !nonneg_ok(rb)) {
		result = ENG_EINVAL;
		goto out;
	}
	if ((m->curvature.present && (m->curvature.ratio != 0 || m->curvature.radius != 0)) ||
	    m->damping.model == ENG_DAMP_SQUIRE_WHITEHOUSE) {
		result = ENG_EUNSUPPORTED;
		goto out;
	}
	for (int i = 0; i < m->ncomponents; i++)
		if (m->components[i].type == ENG_COMP_SHOCK_SUB) {
			result = ENG_EUNSUPPORTED;
			goto out;
		}
	f = calloc(1, sizeof(*f));
	if (!f) {
		result = ENG_ENOMEM;
		goto out;
	}
	if ((result = make_mesh(m, o, hmax, &f->z, &f->nnodes)) != ENG_OK)
		goto out;
	f->ndof = ENG_FEM3D_DOF * f->nnodes;
	int bw = ENG_FEM3D_BAND;
	if ((result = eng_band_alloc(&f->M, f->ndof, bw, bw)) != ENG_OK ||
	    (result = eng_band_alloc(&f->K, f->ndof, bw, bw)) != ENG_OK ||
	    (result = eng_band_alloc(&f->C, f->ndof, bw, bw)) != ENG_OK)
		goto out;
	f->fixed = calloc((size_t)f->ndof, 1);
	if (!f->fixed) {
		result = ENG_ENOMEM;
		goto out;
	}
	for (int e = 0; e + 1 < f->nnodes; e++) {
		double L = f->z[e + 1] - f->z[e];
		int is = eng_model_section_at(m, 0.5 * (f->z[e] + f->z[e + 1]));
		if (is < 0 || !(L > 0)) {
			result = ENG_EINVAL;
			goto out;
		}
		fem_sec s;
		section_props(m, &m->sections[is], &s);
		if ((result = add_element(f, e, &s, L, o ? o->spin : 0.0)) != ENG_OK)
			goto out;
	}
	int r = ENG_OK, last = f->nnodes - 1, db = ENG_FEM3D_DOF * last;
	for (int i = 0; i < m->ncomponents; i++) {
		const eng_component *c = &m->components[i];
		int d = ENG_FEM3D_DOF * eng_fem3d_node_at(f, c->at);
		if (c->type == ENG_COMP_STABILIZER) {
			if (isinf(c->stiffness)) {
				f->fixed[d + UX] = f->fixed[d + UY] = 1;
			} else {
				if (!nonneg_ok(c->stiffness) || !nonneg_ok(c->damping)) {
					result = ENG_EINVAL;
					goto out;
				}
				r |= eng_band_add(&f->K, d + UX, d + UX, c->stiffness);
				r |= eng_band_add(&f->K, d + UY, d + UY, c->stiffness);
				r |= eng_band_add(&f->C, d + UX, d + UX, c->damping);
				r |= eng_band_add(&f->C, d + UY, d + UY, c->damping);
			}
		} else if (c->type == ENG_COMP_MASS) {
			if (!nonneg_ok(c->mass) || !nonneg_ok(c->inertia)) {
				result = ENG_EINVAL;
				goto out;
			}
			for (int k = UX; k <= UZ; k++)
				r |= eng_band_add(&f->M, d + k, d + k, c->mass);
			r |= eng_band_add(&f->M, d + RZ, d + RZ, c->inertia);
		}
	}
	if (!nonneg_ok(m->bit.mass) || !nonneg_ok(m->bit.inertia)) {
		result = ENG_EINVAL;
		goto out;
	}
	for (int k = UX; k <= UZ; k++)
		r |= eng_band_add(&f->M, db + k, db + k, m->bit.mass);
	r |= eng_band_add(&f->M, db + RZ, db + RZ, m->bit.inertia);
	if (r) {
		result = ENG_ERANGE;
		goto out;
	}
	f->fixed[UZ] = f->fixed[RZ] = 1; /* the string above holds the top axially and drives it */
	if (m->bit.axial.fixed)
		f->fixed[db + UZ] = 1;
	if (m->bit.torsional.fixed)
		f->fixed[db + RZ] = 1;
	if ((result = apply_lateral(f, 0, &m->top.lateral, 1)) != ENG_OK ||
	    (result = apply_lateral(f, last, &m->bit.lateral, 0)) != ENG_OK)
		goto out;
	/* Rayleigh damping C += a M + b K (after every stiffness and mass is in) */
	if ((ra > 0 && (result = eng_band_axpy(&f->C, ra, &f->M)) != ENG_OK) ||
	    (rb > 0 && (result = eng_band_axpy(&f->C, rb, &f->K)) != ENG_OK))
		goto out;
	*out = f;
	f = NULL;
out:
	eng_fem3d_free(f);
	return result;
}

void eng_fem3d_free(eng_fem3d *f)
{
	if (!f)
		return;
	free(f->z);
	eng_band_free(&f->M);
	eng_band_free(&f->K);
	eng_band_free(&f->C);
	free(f->fixed);
	free(f);
}

int eng_fem3d_nnodes(const eng_fem3d *f)
{
	return f->nnodes;
}

int eng_fem3d_ndof(const eng_fem3d *f)
{
	return f->ndof;
}

double eng_fem3d_node_z(const eng_fem3d *f, int node)
{
	return node >= 0 && node < f->nnodes ? f->z[node] : NAN;
}

int eng_fem3d_node_at(const eng_fem3d *f, double z)
{
	int best = 0;
	for (int i = 1; i < f->nnodes; i++)
		if (fabs(f->z[i] - z) < fabs(f->z[best] - z))
			best = i;
	return best;
}

const eng_band *eng_fem3d_mass(const eng_fem3d *f)
{
	return &f->M;
}

const eng_band *eng_fem3d_stiffness(const eng_fem3d *f)
{
	return &f->K;
}

const eng_band *eng_fem3d_damping(const eng_fem3d *f)
{
	return &f->C;
}

const unsigned char *eng_fem3d_fixed(const eng_fem3d *f)
{
	return f->fixed;
}

int eng_fem3d_bending_frequencies(const eng_fem3d *f, int spring_node, double k_node, int nfreq, double *hz,
				  int *nfound)
{
	int result = ENG_OK;
	int *map = NULL, *gl = NULL;
	double *ka = NULL, *ma = NULL, *w = NULL;
	*nfound = 0;
	if (nfreq < 1 || !nonneg_ok(k_node) || spring_node >= f->nnodes) {
		result = ENG_EINVAL;
		goto out;
	}
	/* the xz-plane dofs (ux, ry) of every node, those held removed: band kd = 3 */
	int np = 2 * f->nnodes, n = 0, kd = 3, ld = kd + 1;
	map = malloc(sizeof(int) * (size_t)np);
	gl = malloc(sizeof(int) * (size_t)np);
	if (!map || !gl) {
		result = ENG_ENOMEM;
		goto out;
	}
	for (int p = 0; p < np; p++) {
		int g = ENG_FEM3D_DOF * (p / 2) + (p % 2 ? RY : UX);
		map[p] = f->fixed[g] ? -1 : n;
		if (!f->fixed[g])
			gl[n++] = g;
	}
	if (n < 1) {
		result = ENG_EINVAL;
		goto out;
	}
	ka = calloc((size_t)ld * (size_t)n, sizeof(double));
	ma = calloc((size_t)ld * (size_t)n, sizeof(double));
	w = malloc(sizeof(double) * (size_t)n);
	if (!ka || !ma || !w) {
		result = ENG_ENOMEM;
		goto out;
	}
	for (int j = 0; j < n; j++)
		for (int i = j - kd < 0 ? 0 : j - kd; i <= j; i++) {
			/* upper storage: (i, j) at kd + i - j + j ld */
			ka[kd + i - j + (size_t)j * ld] = eng_band_get(&f->K, gl[i], gl[j]);
			ma[kd + i - j + (size_t)j * ld] = eng_band_get(&f->M, gl[i], gl[j]);
		}
	if (spring_node >= 0 && k_node > 0) {
		int p = map[2 * spring_node];
		if (p >= 0)
			ka[kd + (size_t)p * ld] += k_node;
	}
	lapack_int info = LAPACKE_dsbgv(LAPACK_COL_MAJOR, 'N', 'U', n, kd, kd, ka, ld, ma, ld, w, NULL, 1);
	if (info != 0) {
		result = info > n ? ENG_ESING : ENG_ELAPACK;
		goto out;
	}
	int nf = nfreq < n ? nfreq : n;
	for (int i = 0; i < nf; i++)
		hz[i] = sqrt(fmax(w[i], 0.0)) / (2.0 * M_PI);
	*nfound = nf;
out:
	free(map);
	free(gl);
	free(ka);
	free(ma);
	free(w);
	return result;
}
