/* tests/engine/prop_gen.h: the seeded generator shared by the property tests (test_prop_*):
 * a small xorshift generator, log-uniform draws, and the catalogue of pipes in mixed units.
 * Deterministic: a seed always gives the same string on every machine. */
#ifndef PROP_GEN_H
#define PROP_GEN_H

#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#define PG_IN 0.0254
#define PG_FT 0.3048

typedef struct {
	uint64_t s;
} pg_rng;

static inline void pg_seed(pg_rng *r, uint64_t seed) { r->s = seed * 0x9E3779B97F4A7C15ull + 0x2545F4914F6CDD1Dull; }

static inline double pg_u(pg_rng *r) /* [0, 1) */
{
	r->s ^= r->s << 13;
	r->s ^= r->s >> 7;
	r->s ^= r->s << 17;
	return (double)(r->s >> 11) * 0x1.0p-53;
}

static inline int pg_int(pg_rng *r, int lo, int hi) /* lo..hi inclusive */
{
	return lo + (int)(pg_u(r) * (hi - lo + 1));
}

static inline double pg_log(pg_rng *r, double lo, double hi)
{
	return exp(log(lo) + pg_u(r) * (log(hi) - log(lo)));
}

/* A length in mixed units: whole feet, metres with two decimals, or a raw draw. */
static inline double pg_length(pg_rng *r, double lo, double hi)
{
	double L = pg_log(r, lo, hi);
	switch (pg_int(r, 0, 2)) {
	case 0:
		if (L > 1)
			L = fmax(PG_FT, round(L / PG_FT) * PG_FT);
		break;
	case 1:
		L = fmax(0.01, round(L * 100) / 100);
		break;
	default:
		break;
	}
	return L;
}

/* Pipes (OD, ID) in inches: drill pipe, heavy weight, collars, the 5 x 2.8. */
static const double pg_pipes[][2] = {{5, 2.8}, {5, 4.276}, {3.5, 2.764}, {6.5, 2.8125},
				     {8, 2.8125}, {9.5, 3}, {6.75, 2.25}, {4.75, 2.25}};
#define PG_NPIPES ((int)(sizeof pg_pipes / sizeof pg_pipes[0]))

#endif
