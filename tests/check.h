/* tests/check.h: the tiny assertion layer of the C tests. Each check prints one TAP-like
 * line ("ok - name" or "not ok - name: why"); tests/run.sh counts them. */
#ifndef CHECK_H
#define CHECK_H
#include <math.h>
#include <stdarg.h>
#include <stdio.h>

static int check_failures;

static void check_report(int ok, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void check_report(int ok, const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	fputs(ok ? "ok - " : "not ok - ", stdout);
	vprintf(fmt, ap);
	fputc('\n', stdout);
	va_end(ap);
	fflush(stdout);
	if (!ok)
		check_failures++;
}

/* A boolean check with a printf-style name. */
#define CHECK(cond, ...) check_report((cond) != 0, __VA_ARGS__)

/* |got - want| <= rtol |want|, named, printing both numbers. */
#define CHECK_REL(got, want, rtol, name)                                                     \
	do {                                                                                 \
		double g_ = (got), w_ = (want), r_ = fabs(g_ - w_) / fmax(fabs(w_), 1e-300); \
		check_report(isfinite(g_) && r_ <= (rtol), "%s: got %.12g want %.12g (rel %.2e, tol %.1e)", \
			     (name), g_, w_, r_, (double)(rtol));                            \
	} while (0)

#define CHECK_ABS(got, want, atol, name)                                                     \
	do {                                                                                 \
		double g_ = (got), w_ = (want);                                              \
		check_report(isfinite(g_) && fabs(g_ - w_) <= (atol),                        \
			     "%s: got %.12g want %.12g (tol %.1e)", (name), g_, w_, (double)(atol)); \
		} while (0)

static inline int check_done(void) { return check_failures ? 1 : 0; }

/* The thesis cases (tests/cases, DRILLDYN_CASES overrides): the Makefile compiles in their
 * absolute path so a test finds them from any directory; relative to the root otherwise. */
#ifndef DRILLDYN_TEST_CASES
#define DRILLDYN_TEST_CASES "tests/cases"
#endif
#endif
