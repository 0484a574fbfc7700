/*
 * test_shooting.c: Newton on the stroboscopic map (core/shooting.h), checked against
 * section runs and core/floquet:
 *   - gamma = 2.9 from (1, 3, 0): the attractor is a rotating period-1 orbit, winding -1;
 *     Newton from a point 0.01 away converges quadratically (the residual sequence is
 *     printed; once |F| < 1e-2, |F_next| <= max(50 |F|^2, 1e-10)), the orbit closes to
 *     1e-10 (dop853 at rtol 1e-12) and its section point equals the one the section run
 *     reaches after 300 periods to 1e-8 (the attractor's multiplier 0.38 leaves nothing
 *     of the transient);
 *   - from (-2, -3, -2) the rotating orbit with winding +1, the same checks; gamma = 3.03
 *     from (1, 3, 0) (winding -1) likewise;
 *   - gamma = 2.9, from 0.05 off the attractor: Newton lands on the unstable partner of
 *     the attractor (a real multiplier above +1: the saddle of a saddle-node pair);
 *   - gamma = 2.7: the period-2 attractor (winding 0) as a q = 2 orbit, and an unstable
 *     period-1 orbit (a multiplier beyond -1, found from a point of the period-2
 *     attractor), which numerical integration cannot reach;
 *   - the multipliers agree with gb_floquet_run integrated afresh from the converged
 *     state: the largest to 1e-7 relative, the others to 1e-7 |mu_1| (they are resolved
 *     only to about eps |mu_1|, floquet.h);
 *   - bad specs are refused with the field named.
 */
#include <math.h>
#include <string.h>

#include "core/floquet.h"
#include "core/section.h"
#include "core/shooting.h"
#include "tests/test.h"

static const gb_ode_opts opts = { .rtol = 1e-12, .atol = 1e-14 };

/* The attractor's section point after 300 periods from x0. */
static void attractor(double gamma, const double x0[3], double out[3], int *period,
		      double *winding)
{
	gb_section_spec s;
	gb_section_result r;
	gb_error err = {0};

	memset(&s, 0, sizeof s);
	gb_model_init_paper(&s.model);
	s.model.gamma = gamma;
	memcpy(s.initial, x0, sizeof s.initial);
	s.transient_periods = 300;
	s.sample_periods = 8;
	s.method = &gb_stepper_dop853;
	s.ode = opts;
	GB_CHECK(gb_section_run(&s, NULL, NULL, &r, &err) == GB_OK, "section: %s", err.msg);
	memcpy(out, r.x + 3 * 7, 3 * sizeof(double));
	*period = r.period;
	*winding = r.winding;
	gb_section_result_clear(&r);
}

static gb_status shoot(double gamma, const double guess[3], int q, int wg, long w,
		       gb_shooting_result *r, gb_error *err)
{
	gb_shooting_spec s;

	memset(&s, 0, sizeof s);
	gb_model_init_paper(&s.model);
	s.model.gamma = gamma;
	memcpy(s.guess, guess, sizeof s.guess);
	s.q = q;
	s.winding_given = wg;
	s.winding = w;
	s.tol = 1e-10;
	s.max_iter = 50;
	s.method = &gb_stepper_dop853;
	s.ode = opts;
	return gb_shooting_run(&s, NULL, NULL, r, err);
}

static void print_history(const char *what, const gb_shooting_result *r)
{
	int k;

	printf("%s: %d iterations, winding %ld, |F|:", what, r->iterations, r->winding);
	for (k = 0; k <= r->iterations; k++)
		printf(" %.2e", r->history[k]);
	printf("\n  multipliers %.6e%+.3ei, %.3e, %.3e, stable %d\n", r->mult[0][0],
	       r->mult[0][1], hypot(r->mult[1][0], r->mult[1][1]),
	       hypot(r->mult[2][0], r->mult[2][1]), r->stable);
}

static void check_quadratic(const char *what, const gb_shooting_result *r)
{
	int k;

	for (k = 0; k < r->iterations; k++)
		if (r->history[k] < 1e-2 && r->history[k] > 1e-8)
			GB_CHECK(r->history[k + 1] <= fmax(50 * r->history[k] * r->history[k], 1e-10),
				 "%s: quadratic convergence at iteration %d (%.3g -> %.3g)", what, k,
				 r->history[k], r->history[k + 1]);
}

/* Multipliers against gb_floquet_run from the converged state. */
static void check_floquet(const char *what, double gamma, const gb_shooting_result *r)
{
	gb_model m;
	gb_floquet_result f;
	gb_error err = {0};
	double m1;
	int i;

	gb_model_init_paper(&m);
	m.gamma = gamma;
	GB_CHECK(gb_floquet_run(&m, NULL, r->section, 0.0, r->q * gb_model_period(&m),
				&gb_stepper_dop853, &opts, &f, &err) == GB_OK, "floquet: %s", err.msg);
	GB_CHECK(f.defect <= 1e-9, "%s: floquet defect %.3g (<= 1e-9)", what, f.defect);
	m1 = hypot(r->mult[0][0], r->mult[0][1]);
	GB_CHECK_REL(r->mult[0][0], f.mult[0][0], 1e-7, "%s: mu_1 against floquet", what);
	for (i = 1; i < 3; i++) {
		GB_CHECK_ABS(r->mult[i][0], f.mult[i][0], 1e-7 * m1, "%s: re mu_%d", what, i + 1);
		GB_CHECK_ABS(r->mult[i][1], f.mult[i][1], 1e-7 * m1, "%s: im mu_%d", what, i + 1);
	}
}

static void check_rotating(double gamma, const double x0[3], long want_w)
{
	double a[3], g[3], wind;
	int period, i;
	gb_shooting_result r;
	gb_error err = {0};
	char what[64];

	snprintf(what, sizeof what, "gamma %.2f, winding %+ld", gamma, want_w);
	attractor(gamma, x0, a, &period, &wind);
	GB_CHECK(period == 1 && fabs(wind - (double)want_w) < 1e-9,
		 "%s: the attractor has period %d, winding %g", what, period, wind);
	for (i = 0; i < 3; i++)
		g[i] = a[i] + 0.01;
	GB_CHECK(shoot(gamma, g, 1, 0, 0, &r, &err) == GB_OK, "%s: %s", what, err.msg);
	print_history(what, &r);
	GB_CHECK(r.winding == want_w, "%s: inferred winding %ld", what, r.winding);
	GB_CHECK(r.residual <= 1e-10, "%s: closes to %.3g (<= 1e-10)", what, r.residual);
	GB_CHECK(r.stable, "%s: stable", what);
	check_quadratic(what, &r);
	for (i = 0; i < 3; i++)
		GB_CHECK_ABS(i == 1 ? remainder(r.section[i] - a[i], 2 * M_PI) : r.section[i],
			     i == 1 ? 0 : a[i], 1e-8, "%s: section component %d", what, i);
	check_floquet(what, gamma, &r);
	gb_shooting_result_clear(&r);
}

static void check_saddle(void)
{
	double x0[3] = { 1, 3, 0 }, a[3], g[3], wind;
	int period, i;
	gb_shooting_result r;
	gb_error err = {0};

	attractor(2.9, x0, a, &period, &wind);
	for (i = 0; i < 3; i++)
		g[i] = a[i] + 0.05;
	GB_CHECK(shoot(2.9, g, 1, 0, 0, &r, &err) == GB_OK, "saddle: %s", err.msg);
	print_history("gamma 2.90, saddle", &r);
	GB_CHECK(!r.stable && r.mult[0][0] > 1 && r.mult[0][1] == 0 && r.winding == -1,
		 "saddle: a real multiplier above +1 (%g), winding %ld", r.mult[0][0], r.winding);
	GB_CHECK(r.residual <= 1e-10, "saddle: closes to %.3g (<= 1e-10)", r.residual);
	GB_CHECK(fabs(r.section[0] - a[0]) + fabs(r.section[2] - a[2]) > 1e-3,
		 "saddle: not the attractor");
	check_quadratic("gamma 2.90, saddle", &r);
	check_floquet("gamma 2.90, saddle", 2.9, &r);
	gb_shooting_result_clear(&r);
}

static void check_gamma_27(void)
{
	double x0[3] = { 1, 3, 0 }, a[3], wind;
	int period, i;
	gb_shooting_result r;
	gb_error err = {0};

	attractor(2.7, x0, a, &period, &wind);
	GB_CHECK(period == 2 && fabs(wind) < 1e-9, "gamma 2.7: period %d winding %g", period,
		 wind);
	GB_CHECK(shoot(2.7, a, 2, 0, 0, &r, &err) == GB_OK, "2T: %s", err.msg);
	print_history("gamma 2.70, 2T", &r);
	GB_CHECK(r.stable && r.residual <= 1e-10, "2T: stable, closes (%.3g)", r.residual);
	for (i = 0; i < 3; i++)
		GB_CHECK_ABS(i == 1 ? remainder(r.section[i] - a[i], 2 * M_PI) : r.section[i] - a[i],
			     0, 1e-8, "2T: section component %d", i);
	check_floquet("gamma 2.70, 2T", 2.7, &r);
	gb_shooting_result_clear(&r);

	/* From the same point, q = 1: Newton does not need stability. */
	GB_CHECK(shoot(2.7, a, 1, 0, 0, &r, &err) == GB_OK, "unstable 1T: %s", err.msg);
	print_history("gamma 2.70, unstable 1T", &r);
	GB_CHECK(!r.stable && r.mult[0][0] < -1 && fabs(r.mult[0][1]) == 0,
		 "unstable 1T: a real multiplier beyond -1 (%g)", r.mult[0][0]);
	GB_CHECK(r.residual <= 1e-10, "unstable 1T: closes to %.3g (<= 1e-10)", r.residual);
	check_quadratic("gamma 2.70, unstable 1T", &r);
	check_floquet("gamma 2.70, unstable 1T", 2.7, &r);
	gb_shooting_result_clear(&r);
}

static void check_invalid(void)
{
	double g[3] = { 1, 3, 0 };
	gb_shooting_result r;
	gb_error err = {0};

	GB_CHECK(shoot(2.9, g, 0, 0, 0, &r, &err) == GB_EINVAL && strcmp(err.field, "q") == 0,
		 "q = 0 refused (%s)", err.field);
	gb_shooting_result_clear(&r);
	gb_shooting_result_clear(NULL);
}

int main(void)
{
	double a[3] = { 1, 3, 0 }, b[3] = { -2, -3, -2 };

	check_rotating(2.9, a, -1);
	check_rotating(2.9, b, +1);
	check_rotating(3.03, a, -1);
	check_saddle();
	check_gamma_27();
	check_invalid();
	return gb_test_done();
}
