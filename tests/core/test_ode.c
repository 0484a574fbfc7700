/*
 * test_ode.c: the steppers and the driver, on exact solutions first (GSL's habit), then
 * on the gimbal model against a tight dopri5 reference.
 *   - harmonic oscillator x'' = -x: dopri5 global error at rtol 1e-10 (tolerance 1e-8,
 *     the usual factor of ~100 between rtol and the global error over a few periods);
 *   - y' = y cos t, y = exp(sin t): RK4's observed order from h, h/2, h/4 in [3.9, 4.1];
 *   - the same order on the model (reference dopri5 at rtol 1e-13);
 *   - dense output of dopri5 (order 4) and the Hermite interpolant of RK4 (order 3)
 *     against the exact solution inside steps;
 *   - steps land exactly on the stop times; RHS evaluations are counted as made.
 */
#include <math.h>
#include <string.h>

#include "core/model.h"
#include "core/ode.h"
#include "tests/test.h"

static int osc(double t, const double *x, double *dx, void *p)
{
	(void)t; (void)p;
	dx[0] = x[1];
	dx[1] = -x[0];
	return 0;
}

static int expsin(double t, const double *x, double *dx, void *p)
{
	(void)p;
	dx[0] = x[0] * cos(t);
	return 0;
}

static int model_rhs(double t, const double *x, double *dx, void *p)
{
	gb_model_rhs(p, t, x, 0, dx);
	return 0;
}

/* Integrate sys from (0, x0) to t1 with stops every `stop` (0: none); x0 overwritten. */
static gb_status run(const gb_stepper_type *type, const gb_ode_system *sys, gb_ode_opts o,
		     double t1, double stop, double *x, gb_ode_stats *st, int *landed)
{
	gb_ode *ode = gb_ode_new(type, sys, &o, NULL);
	gb_status rc;
	double next = stop > 0 ? stop : t1;

	if (ode == NULL)
		return GB_ENOMEM;
	rc = gb_ode_reset(ode, 0, x);
	if (landed)
		*landed = 1;
	while (rc == GB_OK && gb_ode_t(ode) < t1) {
		double ts = fmin(next, t1);

		rc = gb_ode_step(ode, ts);
		if (gb_ode_t(ode) > ts && landed)
			*landed = 0;
		if (gb_ode_t(ode) == ts)
			next += stop > 0 ? stop : t1;
	}
	memcpy(x, gb_ode_x(ode), sys->dim * sizeof *x);
	if (st)
		*st = *gb_ode_get_stats(ode);
	gb_ode_free(ode);
	return rc;
}

static void check_oscillator(void)
{
	gb_ode_system sys = { osc, 2, NULL, NULL, NULL };
	gb_ode_opts o = { .rtol = 1e-10, .atol = 1e-12 };
	double x[2] = { 1, 0 };
	gb_ode_stats st;
	int landed;

	GB_CHECK(run(&gb_stepper_dopri5, &sys, o, 20.0, 0.7, x, &st, &landed) == GB_OK, "dopri5 ran");
	GB_CHECK_ABS(x[0], cos(20.0), 1e-8, "dopri5 cos(20)");
	GB_CHECK_ABS(x[1], -sin(20.0), 1e-8, "dopri5 -sin(20)");
	GB_CHECK(landed, "dopri5 never stepped past a stop");
	/* FSAL: 6 per attempted step, plus f at the start and one for the first step guess. */
	GB_CHECK(st.nfe == 6 * (st.accepted + st.rejected) + 2, "dopri5 nfe %lu for %lu+%lu steps",
		 st.nfe, st.accepted, st.rejected);
	/* rk4: 4 per step plus the initial f. */
	{
		gb_ode_opts r = { .h = 0.01 };
		double y[2] = { 1, 0 };

		GB_CHECK(run(&gb_stepper_rk4, &sys, r, 20.0, 0.7, y, &st, &landed) == GB_OK, "rk4 ran");
		GB_CHECK(st.nfe == 4 * st.accepted + 1, "rk4 nfe %lu for %lu steps", st.nfe, st.accepted);
		GB_CHECK(landed, "rk4 never stepped past a stop");
		/* error of RK4 with h = 0.01 over 20: ~ t h^4 / 120 ~ 2e-9 */
		GB_CHECK_ABS(y[0], cos(20.0), 1e-8, "rk4 cos(20)");
	}
}

static double rk4_error(const gb_ode_system *sys, double h, double t1, const double *x0,
			const double *ref)
{
	gb_ode_opts o = { .h = h };
	double x[3], e = 0;
	size_t i;

	memcpy(x, x0, sys->dim * sizeof *x);
	run(&gb_stepper_rk4, sys, o, t1, 0, x, NULL, NULL);
	for (i = 0; i < sys->dim; i++)
		e = fmax(e, fabs(x[i] - ref[i]));
	return e;
}

static void check_rk4_order(void)
{
	gb_ode_system sys = { expsin, 1, NULL, NULL, NULL };
	double x0 = 1, ref = exp(sin(5.0));
	double e1 = rk4_error(&sys, 0.05, 5.0, &x0, &ref);
	double e2 = rk4_error(&sys, 0.025, 5.0, &x0, &ref);
	double e3 = rk4_error(&sys, 0.0125, 5.0, &x0, &ref);
	double p1 = log2(e1 / e2), p2 = log2(e2 / e3);

	printf("rk4 on exp(sin t): errors %.3g %.3g %.3g, orders %.3f %.3f\n", e1, e2, e3, p1, p2);
	GB_CHECK(p1 > 3.9 && p1 < 4.1 && p2 > 3.9 && p2 < 4.1, "rk4 order 4 on exp(sin t)");

	/* The model over one forcing period from (1, 3, 0). */
	{
		gb_model m;
		gb_ode_system ms = { model_rhs, 3, &m, NULL, NULL };
		gb_ode_opts o = { .rtol = 1e-13, .atol = 1e-15 };
		double x[3] = { 1, 3, 0 }, r[3], T;

		gb_model_init_paper(&m);
		T = gb_model_period(&m);
		memcpy(r, x, sizeof r);
		run(&gb_stepper_dopri5, &ms, o, T, 0, r, NULL, NULL);
		e1 = rk4_error(&ms, T / 1000, T, x, r);
		e2 = rk4_error(&ms, T / 2000, T, x, r);
		e3 = rk4_error(&ms, T / 4000, T, x, r);
		p1 = log2(e1 / e2);
		p2 = log2(e2 / e3);
		printf("rk4 on the model over T: errors %.3g %.3g %.3g, orders %.3f %.3f\n",
		       e1, e2, e3, p1, p2);
		GB_CHECK(p1 > 3.8 && p1 < 4.2 && p2 > 3.8 && p2 < 4.2, "rk4 order 4 on the model");
	}
}

/*
 * dop853 on the oscillator: the global error follows the tolerance (measured 4e-11 at
 * rtol 1e-10 over 20, tolerance 1e-9), 12 RHS evaluations per step plus 3 per step
 * whose dense output was used, and it needs far fewer steps than dopri5.
 */
static void check_dop853(void)
{
	gb_ode_system sys = { osc, 2, NULL, NULL, NULL };
	gb_ode_opts o = { .rtol = 1e-10, .atol = 1e-12 };
	double x[2] = { 1, 0 }, y[2] = { 1, 0 };
	gb_ode_stats st, st5;

	GB_CHECK(run(&gb_stepper_dop853, &sys, o, 20.0, 0, x, &st, NULL) == GB_OK, "dop853 ran");
	GB_CHECK_ABS(x[0], cos(20.0), 1e-9, "dop853 cos(20)");
	GB_CHECK_ABS(x[1], -sin(20.0), 1e-9, "dop853 -sin(20)");
	GB_CHECK(st.nfe == 12 * (st.accepted + st.rejected) + 2, "dop853 nfe %lu", st.nfe);
	run(&gb_stepper_dopri5, &sys, o, 20.0, 0, y, &st5, NULL);
	GB_CHECK(st.nfe * 2 < st5.nfe, "dop853 (%lu evals) beats dopri5 (%lu) at 1e-10",
		 st.nfe, st5.nfe);
}

/*
 * GSL's methods through the adapter, on the oscillator over [0, 20] with stops every 0.7
 * at rtol 1e-10: they land on every stop, and their global error is that of a
 * 1e-10-controlled method (GSL's max-norm control; multistep methods drift more:
 * tolerance 1e-7 for all, measured below 1e-8).
 */
static void check_gsl(void)
{
	const char *names[] = { "rk8pd", "rkf45", "rkck", "msadams", "msbdf" };
	gb_ode_system sys = { osc, 2, NULL, NULL, NULL };
	gb_ode_opts o = { .rtol = 1e-10, .atol = 1e-12 };
	size_t i;

	for (i = 0; i < sizeof names / sizeof *names; i++) {
		const gb_stepper_type *type = gb_stepper_find(names[i]);
		double x[2] = { 1, 0 };
		gb_ode_stats st;
		int landed = 0;

		GB_CHECK(type != NULL, "%s registered", names[i]);
		if (type == NULL)
			continue;
		GB_CHECK(run(type, &sys, o, 20.0, 0.7, x, &st, &landed) == GB_OK, "%s ran", names[i]);
		GB_CHECK(landed, "%s landed on every stop", names[i]);
		GB_CHECK_ABS(x[0], cos(20.0), 1e-7, "%s cos(20)", names[i]);
		GB_CHECK_ABS(x[1], -sin(20.0), 1e-7, "%s -sin(20)", names[i]);
		GB_CHECK(st.nfe > st.accepted, "%s counted its evaluations (%lu)", names[i], st.nfe);
	}
}

/*
 * A stiff problem, y' = -1000 (y - cos t) - sin t, y(0) = 1, exact y = cos t: msbdf
 * (finite-difference Jacobian here) is exact to its tolerance with far fewer RHS
 * evaluations than the explicit dopri5, whose step is bounded by stability (3.3/1000).
 */
static int stiff(double t, const double *x, double *dx, void *p)
{
	(void)p;
	dx[0] = -1000.0 * (x[0] - cos(t)) - sin(t);
	return 0;
}

static void check_stiff(void)
{
	gb_ode_system sys = { stiff, 1, NULL, NULL, NULL };
	gb_ode_opts o = { .rtol = 1e-8, .atol = 1e-10 };
	double a = 1, b = 1;
	gb_ode_stats sa, sb;

	GB_CHECK(run(&gb_stepper_msbdf, &sys, o, 10.0, 0, &a, &sa, NULL) == GB_OK, "msbdf ran");
	GB_CHECK(run(&gb_stepper_dopri5, &sys, o, 10.0, 0, &b, &sb, NULL) == GB_OK, "dopri5 ran");
	printf("stiff: msbdf %lu evals, dopri5 %lu evals\n", sa.nfe, sb.nfe);
	GB_CHECK_ABS(a, cos(10.0), 1e-6, "msbdf on the stiff problem");
	GB_CHECK_ABS(b, cos(10.0), 1e-6, "dopri5 on the stiff problem");
	GB_CHECK(sa.nfe * 3 < sb.nfe, "msbdf needs far fewer evaluations (%lu vs %lu)", sa.nfe,
		 sb.nfe);
}

/* Dense output inside every step against the exact oscillator. */
static void check_dense(const gb_stepper_type *type, gb_ode_opts o, double tol)
{
	gb_ode_system sys = { osc, 2, NULL, NULL, NULL };
	double x[2] = { 1, 0 }, emax = 0;
	gb_ode *ode = gb_ode_new(type, &sys, &o, NULL);

	gb_ode_reset(ode, 0, x);
	while (gb_ode_t(ode) < 10) {
		double t0, t1;
		int j;

		if (gb_ode_step(ode, 10) != GB_OK)
			break;
		t0 = gb_ode_t_prev(ode);
		t1 = gb_ode_t(ode);
		for (j = 1; j < 8; j++) {
			double t = t0 + (t1 - t0) * j / 8, y[2];

			gb_ode_dense(ode, t, y);
			emax = fmax(emax, fmax(fabs(y[0] - cos(t)), fabs(y[1] + sin(t))));
		}
	}
	gb_ode_free(ode);
	printf("%s dense output: max error %.3g\n", type->name, emax);
	GB_CHECK(emax < tol, "%s dense output error %.3g < %.3g", type->name, emax, tol);
}

int main(void)
{
	gb_ode_opts d = { .rtol = 1e-10, .atol = 1e-12 }, r = { .h = 0.01 };

	check_oscillator();
	check_rk4_order();
	/* dopri5's dense output is O(h^5) locally, matched to its step error: 1e-8 like the
	 * solution itself. RK4's Hermite cubic is O(h^4) = 1e-8 h^4/384 scale: 1e-9. */
	check_dense(&gb_stepper_dopri5, d, 1e-8);
	check_dense(&gb_stepper_rk4, r, 1e-9);
	/* dop853's dense output is of order 7: as accurate as its steps (measured 6e-11). */
	check_dense(&gb_stepper_dop853, d, 1e-9);
	check_dop853();
	check_gsl();
	check_stiff();
	GB_CHECK(gb_stepper_find("dopri5") == &gb_stepper_dopri5, "find dopri5");
	GB_CHECK(gb_stepper_find("nope") == NULL, "unknown stepper");
	return gb_test_done();
}
