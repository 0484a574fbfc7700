/*
 * test.h: a minimal harness for the test binaries. Every numeric check states its
 * tolerance; a failed check prints what was expected and what came, and the binary
 * exits non-zero at the end (all checks run).
 *
 *   GB_CHECK(cond, "what")                      a condition
 *   GB_CHECK_REL(got, want, rtol, "what")       |got - want| <= rtol |want|
 *   GB_CHECK_ABS(got, want, atol, "what")       |got - want| <= atol
 *   return gb_test_done();                      at the end of main
 */
#ifndef GB_TEST_H
#define GB_TEST_H

#include <math.h>
#include <stdio.h>

static int gb_test_failures;
static int gb_test_checks;

#define GB_CHECK(cond, ...)                                                     \
	do {                                                                    \
		gb_test_checks++;                                               \
		if (!(cond)) {                                                  \
			gb_test_failures++;                                     \
			fprintf(stderr, "FAIL %s:%d: ", __FILE__, __LINE__);    \
			fprintf(stderr, __VA_ARGS__);                           \
			fprintf(stderr, "\n");                                  \
		}                                                               \
	} while (0)

#define GB_CHECK_REL(got, want, rtol, ...)                                      \
	do {                                                                    \
		double g_ = (got), w_ = (want), r_ = (rtol);                    \
		gb_test_checks++;                                               \
		if (!(fabs(g_ - w_) <= r_ * fabs(w_))) {                        \
			gb_test_failures++;                                     \
			fprintf(stderr, "FAIL %s:%d: ", __FILE__, __LINE__);    \
			fprintf(stderr, __VA_ARGS__);                           \
			fprintf(stderr, ": got %.17g want %.17g (rel err %.3g > %.3g)\n", \
				g_, w_, fabs(g_ - w_) / fabs(w_), r_);          \
		}                                                               \
	} while (0)

#define GB_CHECK_ABS(got, want, atol, ...)                                      \
	do {                                                                    \
		double g_ = (got), w_ = (want), a_ = (atol);                    \
		gb_test_checks++;                                               \
		if (!(fabs(g_ - w_) <= a_)) {                                   \
			gb_test_failures++;                                     \
			fprintf(stderr, "FAIL %s:%d: ", __FILE__, __LINE__);    \
			fprintf(stderr, __VA_ARGS__);                           \
			fprintf(stderr, ": got %.17g want %.17g (abs err %.3g > %.3g)\n", \
				g_, w_, fabs(g_ - w_), a_);                     \
		}                                                               \
	} while (0)

static inline int gb_test_done(void)
{
	printf("%d checks, %d failed\n", gb_test_checks, gb_test_failures);
	return gb_test_failures ? 1 : 0;
}

#endif
