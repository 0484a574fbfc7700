/*
 * test_section.c: the section, its period and the Floquet multipliers, checked against
 * each other and across integrators:
 *   - period detection on synthetic points (exact periods 1, 2, 4; rotating orbits with
 *     beta advancing 2 pi per period; a non-periodic sequence gives 0); every period p
 *     of 1..64 found as p from 2 p points (and not from 2 p - 1: p_max = n / 2), none
 *     of its divisors taken; period 6 made of a 2- and a 3-cycle; a period above p_max
 *     and a noisy orbit give 0 with the reason; the turns of a rotating period 3;
 *   - the windows of periods other than powers of two, at the paper's parameters from
 *     (1, 3, 0) (verified beside this test by 5000-period simulate runs from six starts,
 *     dop853 rtol 1e-10, and by shooting: multipliers 0.136, -0.481, 0.026): gamma 2.52
 *     period 3, winding -2 / 3; 2.75 period 5, winding 0 / 5; 2.85 period 20, winding
 *     15 / 20; found after 300 and after 2000 transient periods, at period_tol 1e-6 and
 *     1e-3 (nothing smaller repeats within 1e-3), with two integrators, the orbit
 *     closing after p T and stable;
 *   - a chaotic value, gamma 2.6: period 0 (none up to 64 over 128 points, the nearest
 *     repetition more than 1e-2 away) and a positive largest Lyapunov exponent (more
 *     than 3 standard errors above 0, 1000 periods);
 *   - at gamma = 2.9 (period 1, rotating: winding -1) and gamma = 2.7 (period 2) from
 *     (1, 3, 0) after 300 periods: the orbit found on the section closes after p T
 *     (defect below 1e-6, the detection tolerance) and its Floquet multipliers are all
 *     inside the unit circle (a stable orbit, as the convergence that found it implies;
 *     the two smallest, 1e-8 and below, are resolved only to eps |mu_1|, so no product
 *     identity is checked here: test_lyapunov checks the exponents against ln |mu| / T);
 *   - the classification (period and winding) is the same with dop853 at rtol 1e-9,
 *     dopri5 at rtol 1e-11 and taylor at rtol 1e-11 at eight values of gamma, and
 *     taylor's section points on a periodic attractor are dopri5's as a set of points
 *     (TAYLOR_SECTION_TOL; measured 7.4e-9 at the period 20, 1.3e-10 and below at the others);
 *   - with a periodic torque (the torque's series in the section run): taylor against
 *     dop853, both at 1e-12, over 20 periods from (1, 3, 0), within 1e-8;
 *   - the early end of the transient (settle_tol 1e-9, taylor at rtol 1e-8) against the
 *     whole transient from (1, 3, 0): at gamma 2.9 (period 1, winding -1: beta unwrapped,
 *     so the wound-on turns are checked too) and 2.7 (period 2: the phase of the full
 *     transient) the points within settle_tol plus both samples' residuals, element by
 *     element with beta not reduced, after fewer transient periods; at 2.6 (chaos) the
 *     whole transient runs;
 *   - a start whose beta has grown by many turns (a follow-mode branch's handoff: at gamma
 *     3.0656, beta 333455.19558564265 after 73 values on R+) gives the sample of the same
 *     start with beta reduced modulo 2 pi (dop853 rtol 1e-8, 600 + 128 periods): period 4
 *     (as 3000 periods give) both, the points within 1e-8 element by element once the
 *     whole turns are taken off (integrated at the large beta itself, the points scattered
 *     by 4.6e-7 and read period 8);
 *   - the early end's linear test (section.h) near the period doubling of the branch from
 *     (1, 3, 0) above gamma 3.08 (taylor rtol 1e-6, settle_tol 1e-7, as the paper-size
 *     diagram; start: that branch's state at 3.081): at 3.082 (cycle tested p = 2,
 *     multiplier 0.83) the transient ends early, with the whole transient's period and
 *     points within settle_tol plus both residuals, and its multiplier is that of an
 *     independent monodromy (gb_floquet_run over p T from the sample's first point)
 *     within 1e-3; at 3.083 (0.90: at the cut) the whole transient runs and gives the
 *     full run's points exactly.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core/floquet.h"
#include "core/lyapunov.h"
#include "core/section.h"
#include "tests/test.h"

static void check_synthetic(void)
{
	double x[3 * 64], r;
	int i;

	for (i = 0; i < 64; i++) {           /* period 2, rotating: beta += 2 pi per step */
		x[3 * i] = (i % 2) ? 0.5 : -0.5;
		x[3 * i + 1] = 1.0 - 2 * M_PI * i + ((i % 2) ? 0.1 : 0);
		x[3 * i + 2] = 0.3;
	}
	GB_CHECK(gb_section_period(x, 64, 1e-9, &r) == 2 && r < 1e-9, "period 2, rotating");
	for (i = 0; i < 64; i++)
		x[3 * i] = (i % 4 == 3) ? 0.7 : (i % 2) ? 0.5 : -0.5;
	GB_CHECK(gb_section_period(x, 64, 1e-9, &r) == 4, "period 4");
	for (i = 0; i < 64; i++) {
		x[3 * i] = 0.1;
		x[3 * i + 1] = 2.0 + 2 * M_PI * 3 * i;
		x[3 * i + 2] = -0.2;
	}
	GB_CHECK(gb_section_period(x, 64, 1e-9, &r) == 1, "period 1");
	for (i = 0; i < 64; i++)
		x[3 * i] = sin(1.0 + i);             /* quasi-periodic: no period */
	GB_CHECK(gb_section_period(x, 64, 1e-6, &r) == 0 && r > 0.1, "no period (%.3g)", r);
	GB_CHECK(gb_section_period(x, 3, 1e-6, &r) == 0, "too few points for any period");
}

/* Point i of a pseudo-random cycle of length p: distinct phases, |x| < 1. */
static void cycle_point(long i, long p, double *x)
{
	unsigned long h = (unsigned long)(i % p) * 2654435761UL + 12345UL;

	x[0] = (double)(h % 1000) / 1000.0 - 0.5;
	x[1] = (double)(h / 1000 % 1000) / 500.0 - 1.0 + 2 * M_PI * (double)(i / p) * 7;
	x[2] = (double)(h / 1000000 % 1000) / 1000.0;
}

static void check_every_period(void)
{
	static double x[3 * 200];
	gb_section_class c;
	long p, i;

	for (p = 1; p <= GB_SECTION_PERIOD_MAX; p++) {
		for (i = 0; i < 2 * p; i++)
			cycle_point(i, p, x + 3 * i);
		gb_section_classify(x, 2 * p, 1e-9, &c);
		GB_CHECK(c.period == p && c.reason == GB_SECTION_FOUND && c.turns == 7 &&
			 c.period_max == p, "period %ld from %ld points: got %d (p_max %d, turns "
			 "%ld)", p, 2 * p, c.period, c.period_max, c.turns);
		if (p > 1) {
			gb_section_classify(x, 2 * p - 1, 1e-9, &c);
			GB_CHECK(c.period == 0 && c.reason == GB_SECTION_NONE &&
				 c.period_max == p - 1, "period %ld not from %ld points (got %d)",
				 p, 2 * p - 1, c.period);
		}
	}
	/* 6 = lcm(2, 3): neither the 2-cycle nor the 3-cycle alone repeats */
	for (i = 0; i < 64; i++) {
		x[3 * i] = (i % 2) ? 0.25 : -0.25;
		x[3 * i + 1] = (i % 3) * 0.5;
		x[3 * i + 2] = 0;
	}
	gb_section_classify(x, 64, 1e-6, &c);
	GB_CHECK(c.period == 6 && c.period_max == 32, "period 6 (got %d)", c.period);
	/* a rotating period 3 that turns beta -2 times over its three periods */
	for (i = 0; i < 64; i++) {
		x[3 * i] = 0.1 * (double)(i % 3);
		x[3 * i + 1] = -0.2 + 0.3 * (double)(i % 3) - 2 * M_PI * 2 * (double)(i / 3);
		x[3 * i + 2] = 0;
	}
	gb_section_classify(x, 64, 1e-6, &c);
	GB_CHECK(c.period == 3 && c.turns == -2, "period 3, turns -2 (got %d, %ld)", c.period,
		 c.turns);
	/* period 40 from 64 points: above p_max = 32; from 80 points: found */
	for (i = 0; i < 80; i++)
		cycle_point(i, 40, x + 3 * i);
	gb_section_classify(x, 64, 1e-9, &c);
	GB_CHECK(c.period == 0 && c.reason == GB_SECTION_NONE && c.period_max == 32,
		 "period 40 is not detectable from 64 points (got %d)", c.period);
	GB_CHECK(strcmp(gb_section_reason_str(c.reason), "none-up-to-limit") == 0, "reason");
	gb_section_classify(x, 80, 1e-9, &c);
	GB_CHECK(c.period == 40 && c.period_max == 40, "period 40 from 80 points");
	/* a period 20 with noise 1e-8: found at 1e-6; with noise 1e-4: none, residual ~1e-4 */
	for (i = 0; i < 128; i++) {
		cycle_point(i, 20, x + 3 * i);
		x[3 * i + 2] += 1e-8 * sin(1.0 + 3.7 * (double)i);
	}
	gb_section_classify(x, 128, 1e-6, &c);
	GB_CHECK(c.period == 20 && c.residual < 2e-8, "noisy period 20 (got %d)", c.period);
	for (i = 0; i < 128; i++)
		x[3 * i + 2] += 1e-4 * sin(2.0 + 1.3 * (double)i);
	gb_section_classify(x, 128, 1e-6, &c);
	GB_CHECK(c.period == 0 && c.best % 20 == 0 && c.residual > 1e-5 && c.residual < 3e-4,
		 "period 20 under noise 1e-4 at 1e-6: none, the best candidate a multiple of 20 "
		 "(%d, %.2g)", c.best, c.residual);
	gb_section_classify(x, 1, 1e-6, &c);
	GB_CHECK(c.period == 0 && c.reason == GB_SECTION_TOO_SHORT && c.period_max == 0,
		 "one point: no period detectable");
	GB_CHECK(strcmp(gb_section_reason_str(c.reason), "sample-too-short") == 0, "reason");
}

static void run_long(double gamma, const gb_stepper_type *m, double rtol, long transient,
		     long samples, gb_section_result *r)
{
	gb_section_spec s;
	gb_error err;

	memset(&s, 0, sizeof s);
	gb_model_init_paper(&s.model);
	s.model.gamma = gamma;
	s.initial[0] = 1;
	s.initial[1] = 3;
	s.transient_periods = transient;
	s.sample_periods = samples;
	s.method = m;
	s.ode.rtol = rtol;
	s.ode.atol = rtol / 100;
	GB_CHECK(gb_section_run(&s, NULL, NULL, r, &err) == GB_OK, "section at %g: %s", gamma,
		 err.msg);
}

static void run(double gamma, const gb_stepper_type *m, double rtol, gb_section_result *r)
{
	run_long(gamma, m, rtol, 300, 64, r);
}

static void check_floquet(double gamma, int want_period, long want_turns)
{
	double want_winding = (double)want_turns / want_period;
	gb_section_result r;
	gb_floquet_result f;
	gb_model m;
	gb_ode_opts o = { .rtol = 1e-12, .atol = 1e-14 };
	double T, det;
	int i;


	run(gamma, &gb_stepper_dop853, 1e-10, &r);
	printf("gamma %.2f: period %d (residual %.2e), winding %+.4f\n", gamma, r.period,
	       r.residual, r.winding);
	GB_CHECK(r.period == want_period, "gamma %g: period %d (want %d)", gamma, r.period,
		 want_period);
	GB_CHECK_ABS(r.winding, want_winding, 1e-9, "gamma %g: winding", gamma);
	GB_CHECK(r.cls.turns == want_turns && r.cls.reason == GB_SECTION_FOUND &&
		 r.cls.period_max == 32, "gamma %g: winding %ld / %d (want %ld / %d)", gamma,
		 r.cls.turns, r.period, want_turns, want_period);
	{
		gb_section_class c;

		/* nothing shorter nearly repeats: the same period at a tolerance 1000x looser */
		gb_section_classify(r.x, r.n, 1e-3, &c);
		GB_CHECK(c.period == want_period, "gamma %g: period %d at period_tol 1e-3", gamma,
			 c.period);
	}
	gb_model_init_paper(&m);
	m.gamma = gamma;
	T = gb_model_period(&m);
	if (r.period > 0) {
		/* the last section point sits at tau = (300 + 63) T */
		GB_CHECK(gb_floquet_run(&m, NULL, r.end, 363 * T, r.period * T, &gb_stepper_dop853,
					&o, &f, NULL) == GB_OK, "monodromy");
		det = f.monodromy[0] * (f.monodromy[4] * f.monodromy[8] - f.monodromy[5] * f.monodromy[7]) -
		      f.monodromy[1] * (f.monodromy[3] * f.monodromy[8] - f.monodromy[5] * f.monodromy[6]) +
		      f.monodromy[2] * (f.monodromy[3] * f.monodromy[7] - f.monodromy[4] * f.monodromy[6]);
		printf("  multipliers |mu| %.4g %.4g %.4g, defect %.2e, det %.4g\n",
		       hypot(f.mult[0][0], f.mult[0][1]), hypot(f.mult[1][0], f.mult[1][1]),
		       hypot(f.mult[2][0], f.mult[2][1]), f.defect, det);
		GB_CHECK(f.defect < 1e-6, "the orbit closes after %d T (%.2e)", r.period, f.defect);
		for (i = 0; i < 3; i++)
			GB_CHECK(hypot(f.mult[i][0], f.mult[i][1]) < 1, "multiplier %d inside the "
				 "unit circle: a stable orbit", i);
	}
	gb_section_result_clear(&r);
}

/*
 * Max section-point difference of taylor and dopri5 (both rtol 1e-11) on a periodic
 * attractor after 300 periods: both sit on the orbit to their global error.
 */
#define TAYLOR_SECTION_TOL 1e-7

/*
 * Distance of point x from the nearest of n points y (max norm, beta modulo 2 pi): a long
 * transient may enter a cycle of p points at another of them with another method.
 */
static double set_dist(const double *x, const double *y, long n)
{
	double best = INFINITY;
	long j;

	for (j = 0; j < n; j++) {
		const double *q = y + 3 * j;

		best = fmin(best, fmax(fabs(x[0] - q[0]), fmax(fabs(remainder(x[1] - q[1], 2 * M_PI)),
							       fabs(x[2] - q[2]))));
	}
	return best;
}

static void check_two_integrators(void)
{
	const double g[8] = { 2.52, 2.55, 2.65, 2.7, 2.75, 2.85, 2.9, 3.05 };
	int i;

	for (i = 0; i < 8; i++) {
		gb_section_result a, b, c;
		double d = 0;
		long k;

		run(g[i], &gb_stepper_dop853, 1e-9, &a);
		run(g[i], &gb_stepper_dopri5, 1e-11, &b);
		run(g[i], &gb_stepper_taylor, 1e-11, &c);
		GB_CHECK(a.period == b.period, "gamma %g: same period with two integrators "
			 "(%d, %d)", g[i], a.period, b.period);
		GB_CHECK(c.period == b.period, "gamma %g: same period with taylor (%d, %d)", g[i],
			 c.period, b.period);
		if (a.period > 0)
			GB_CHECK_ABS(a.winding, b.winding, 1e-9, "gamma %g: same winding", g[i]);
		if (b.period > 0)
			GB_CHECK_ABS(c.winding, b.winding, 1e-9, "gamma %g: same winding (taylor)",
				     g[i]);
		for (k = 0; b.period > 0 && k < c.n; k++)   /* the orbit as a set of points */
			d = fmax(d, set_dist(c.x + 3 * k, b.x, b.n));
		GB_CHECK(d <= TAYLOR_SECTION_TOL, "gamma %g: taylor 1e-11 - dopri5 1e-11 on the "
			 "section points of the attractor: %.3g", g[i], d);
		printf("gamma %g: period %d, taylor - dopri5 on the section %.3g\n", g[i],
		       b.period, d);
		gb_section_result_clear(&a);
		gb_section_result_clear(&b);
		gb_section_result_clear(&c);
	}
}

/* The windows are attractors, not transients: the same after 2000 transient periods. */
static void check_settled(void)
{
	const double g[3] = { 2.52, 2.75, 2.85 };
	const int want[3] = { 3, 5, 20 };
	int i;

	for (i = 0; i < 3; i++) {
		gb_section_result r;

		run_long(g[i], &gb_stepper_dop853, 1e-10, 2000, 128, &r);
		printf("gamma %.2f after 2000 T: period %d (residual %.2e, p_max %d), winding "
		       "%ld / %d\n", g[i], r.period, r.residual, r.cls.period_max, r.cls.turns,
		       r.period);
		GB_CHECK(r.period == want[i] && r.residual < 1e-6, "gamma %g after 2000 T: period "
			 "%d (want %d)", g[i], r.period, want[i]);
		gb_section_result_clear(&r);
	}
}

/* gamma 2.6: no period up to 64, and chaos by its exponent. */
static void check_chaos(void)
{
	gb_section_result r;
	gb_lyapunov_spec ls;
	gb_lyapunov_result lr;
	gb_error err;

	run_long(2.6, &gb_stepper_dop853, 1e-10, 300, 128, &r);
	printf("gamma 2.60: period %d (%s, p_max %d), nearest repetition %d at %.3g\n",
	       r.period, gb_section_reason_str(r.cls.reason), r.cls.period_max, r.cls.best,
	       r.residual);
	GB_CHECK(r.period == 0 && r.cls.reason == GB_SECTION_NONE && r.cls.period_max == 64 &&
		 r.residual > 1e-2, "gamma 2.6: no period up to 64 (got %d, residual %.3g)",
		 r.period, r.residual);
	memset(&ls, 0, sizeof ls);
	gb_model_init_paper(&ls.model);
	ls.model.gamma = 2.6;
	memcpy(ls.initial, r.x, sizeof ls.initial);   /* a section time: phase 0 */
	ls.periods = 1000;
	ls.method = &gb_stepper_dop853;
	ls.ode.rtol = 1e-10;
	ls.ode.atol = 1e-12;
	GB_CHECK(gb_lyapunov_run(&ls, NULL, NULL, &lr, &err) == GB_OK, "lyapunov: %s", err.msg);
	printf("  largest exponent %+.5f +- %.1e\n", lr.exponents[0], lr.error[0]);
	GB_CHECK(lr.exponents[0] > 3 * lr.error[0] && lr.exponents[0] > 1e-3,
		 "gamma 2.6: a positive largest exponent (%g +- %g)", lr.exponents[0],
		 lr.error[0]);
	gb_section_result_clear(&r);
}

/* The torque's series in section runs: taylor against dop853 with m = 0.3 sin(0.5 tau). */
static void check_taylor_torque(void)
{
	gb_section_spec s;
	gb_section_result a, b;
	gb_error err;
	double d = 0;
	long k;

	memset(&s, 0, sizeof s);
	gb_model_init_paper(&s.model);
	s.model.gamma = 2.9;
	s.initial[0] = 1;
	s.initial[1] = 3;
	s.transient_periods = 0;
	s.sample_periods = 20;
	s.torque.kind = GB_TORQUE_PERIODIC;
	s.torque.amplitude = 0.3;
	s.torque.omega = 0.5;
	s.method = &gb_stepper_dop853;
	s.ode.rtol = 1e-12;
	s.ode.atol = 1e-14;
	GB_CHECK(gb_section_run(&s, NULL, NULL, &a, &err) == GB_OK, "dop853 with a torque");
	s.method = &gb_stepper_taylor;
	GB_CHECK(gb_section_run(&s, NULL, NULL, &b, &err) == GB_OK, "taylor with a torque");
	for (k = 0; k < 3 * a.n && k < 3 * b.n; k++)
		d = fmax(d, fabs(a.x[k] - b.x[k]));
	GB_CHECK(a.n == 20 && b.n == 20 && d <= 1e-8, "periodic torque: taylor - dop853 on "
		 "20 section points: %.3g", d);
	printf("periodic torque: taylor - dop853 over 20 T %.3g\n", d);
	gb_section_result_clear(&a);
	gb_section_result_clear(&b);
}

static void check_early_end(void)
{
	const double g[3] = { 2.9, 2.7, 2.6 };
	int i;

	for (i = 0; i < 3; i++) {
		gb_section_spec s;
		gb_section_result a, b;
		double d = 0;
		long k;
		int j;

		memset(&s, 0, sizeof s);
		gb_model_init_paper(&s.model);
		s.model.gamma = g[i];
		s.initial[0] = 1;
		s.initial[1] = 3;
		s.transient_periods = 300;
		s.sample_periods = 64;
		s.method = &gb_stepper_taylor;
		s.ode.rtol = 1e-8;
		s.ode.atol = 1e-10;
		GB_CHECK(gb_section_run(&s, NULL, NULL, &a, NULL) == GB_OK, "full at %g", g[i]);
		s.settle_tol = 1e-9;
		GB_CHECK(gb_section_run(&s, NULL, NULL, &b, NULL) == GB_OK, "early at %g", g[i]);
		for (k = 0; k < 3 * a.n; k++)
			d = fmax(d, fabs(a.x[k] - b.x[k]));
		j = a.period > 0;
		printf("gamma %.2f early end: %ld transient periods (p %d, redone %d), period %d "
		       "(full %d), points within %.3g (residuals %.2g, %.2g)\n", g[i],
		       b.transient_used, b.settle_period, b.settle_redone, b.period, a.period, d,
		       a.residual, b.residual);
		GB_CHECK(a.transient_used == 300 && a.settle_period == 0, "full runs 300");
		if (j) {
			GB_CHECK(b.period == a.period && b.transient_used < 100 &&
				 b.settle_period % a.period == 0 && !b.settle_redone,
				 "gamma %g: period %d after %ld periods", g[i], b.period,
				 b.transient_used);
			GB_CHECK(d <= 1e-9 + a.residual + b.residual, "gamma %g: early points within "
				 "%.3g of full", g[i], d);
		} else {
			GB_CHECK(b.period == 0 && b.transient_used == 300 && d == 0,
				 "gamma %g (chaos): the whole transient, the same points", g[i]);
		}
		gb_section_result_clear(&a);
		gb_section_result_clear(&b);
	}
}

static void check_large_beta(void)
{
	const double b = 333455.19558564265, off = b - remainder(b, 2 * M_PI);
	gb_section_spec s;
	gb_section_result big, small;
	double d = 0;
	long k;

	memset(&s, 0, sizeof s);
	gb_model_init_paper(&s.model);
	s.model.gamma = 3.0656;
	s.initial[0] = 0.076054230712457413;
	s.initial[1] = b;
	s.initial[2] = 0.20042749417576558;
	s.transient_periods = 600;
	s.sample_periods = 128;
	s.method = &gb_stepper_dop853;
	s.ode.rtol = 1e-8;
	s.ode.atol = 1e-10;
	GB_CHECK(gb_section_run(&s, NULL, NULL, &big, NULL) == GB_OK, "large beta runs");
	s.initial[1] = remainder(b, 2 * M_PI);
	GB_CHECK(gb_section_run(&s, NULL, NULL, &small, NULL) == GB_OK, "reduced beta runs");
	for (k = 0; k < 3 * big.n && k < 3 * small.n; k++)
		d = fmax(d, fabs(big.x[k] - (k % 3 == 1 ? off : 0) - small.x[k]));
	printf("beta %.17g: period %d (residual %.3g), reduced: %d (%.3g), points within %.3g\n",
	       b, big.period, big.residual, small.period, small.residual, d);
	GB_CHECK(big.period == 4 && small.period == 4, "gamma 3.0656: period 4 from a large "
		 "beta (%d) and from its reduction (%d)", big.period, small.period);
	GB_CHECK(big.n == 128 && small.n == 128 && d <= 1e-8, "the same points less the turns: "
		 "%.3g", d);
	gb_section_result_clear(&big);
	gb_section_result_clear(&small);
}

static void check_linear_end(void)
{
	const double g[2] = { 3.082, 3.083 };
	int i;

	for (i = 0; i < 2; i++) {
		gb_section_spec s;
		gb_section_result a, b;
		gb_floquet_result f;
		double d = 0, mu = -1;
		long k;

		memset(&s, 0, sizeof s);
		gb_model_init_paper(&s.model);
		s.model.gamma = g[i];
		s.initial[0] = -0.02542244535796239;
		s.initial[1] = -0.2038548956548567;
		s.initial[2] = -0.1423799614967477;
		s.transient_periods = 300;
		s.sample_periods = 64;
		s.method = &gb_stepper_taylor;
		s.ode.rtol = 1e-6;
		s.ode.atol = 1e-8;
		GB_CHECK(gb_section_run(&s, NULL, NULL, &a, NULL) == GB_OK, "full at %g", g[i]);
		s.settle_tol = 1e-7;
		GB_CHECK(gb_section_run(&s, NULL, NULL, &b, NULL) == GB_OK, "early at %g", g[i]);
		for (k = 0; k < 3 * a.n && k < 3 * b.n; k++)
			d = fmax(d, fabs(a.x[k] - b.x[k]));
		if (b.settle_period > 0 && gb_floquet_run(&s.model, NULL, b.x, 0.0,
				b.settle_period * gb_model_period(&s.model), &gb_stepper_dop853,
				&(gb_ode_opts){ 1e-10, 1e-12, 0, 0, 0 }, &f, NULL) == GB_OK)
			mu = hypot(f.mult[0][0], f.mult[0][1]);
		printf("gamma %.3f linear test: p %d, multiplier %.4f (monodromy %.4f), %ld "
		       "transient periods, period %d (full %d), points within %.3g\n", g[i],
		       b.settle_period, b.settle_mu, mu, b.transient_used, b.period, a.period, d);
		GB_CHECK(b.period == 1 && a.period == 1, "gamma %g: period 1", g[i]);
		if (i == 0) {
			GB_CHECK(b.transient_used < 300 && b.settle_mu < GB_SECTION_SETTLE_MU &&
				 !b.settle_redone && d <= 1e-7 + a.residual + b.residual,
				 "gamma %g: ends early (%ld) within 1e-7 (%.3g)", g[i],
				 b.transient_used, d);
			GB_CHECK(fabs(mu - b.settle_mu) <= 1e-3, "the multiplier %.6f, monodromy's "
				 "%.6f", b.settle_mu, mu);
		} else {
			GB_CHECK(b.settle_mu >= GB_SECTION_SETTLE_MU && b.transient_used == 300 &&
				 b.settle_period == 0 && d == 0, "gamma %g: multiplier %.4f at the "
				 "cut: the whole transient, the same points", g[i], b.settle_mu);
		}
		gb_section_result_clear(&a);
		gb_section_result_clear(&b);
	}
}

int main(void)
{
	check_large_beta();
	check_linear_end();
	check_early_end();
	check_synthetic();
	check_every_period();
	check_floquet(2.9, 1, -1);
	check_floquet(2.7, 2, 0);
	check_floquet(2.52, 3, -2);
	check_floquet(2.75, 5, 0);
	check_floquet(2.85, 20, 15);
	check_settled();
	check_chaos();
	check_two_integrators();
	check_taylor_torque();
	return gb_test_done();
}
