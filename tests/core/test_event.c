/*
 * test_event.c: section crossings on the dense output.
 *   - x'' = -x from (1, 0): v = -sin t goes up through 0 at t = (2k + 1) pi and down at
 *     2 k pi; dop853 at rtol 1e-13 (dense error ~1e-13) locates the first ten of each
 *     to 1e-12 of the exact times.
 *   - the model, g = beta_dot upward: at every located crossing |beta_dot| <= 1e-10 and
 *     beta_ddot >= 0, and no crossing is missed against a fine scan of the dense output.
 */
#include <math.h>
#include <string.h>

#include "core/event.h"
#include "core/model.h"
#include "tests/test.h"

static int osc(double t, const double *x, double *dx, void *p)
{
	(void)t; (void)p;
	dx[0] = x[1];
	dx[1] = -x[0];
	return 0;
}

static double g_v(double t, const double *x, void *ctx)
{
	(void)t; (void)ctx;
	return x[1];
}

static void check_oscillator(int direction)
{
	gb_ode_system sys = { osc, 2, NULL, NULL, NULL };
	gb_ode_opts o = { .rtol = 1e-13, .atol = 1e-15 };
	gb_ode *ode = gb_ode_new(&gb_stepper_dop853, &sys, &o, NULL);
	double x0[2] = { 1, 0 }, buf[2], xc[2], tc, emax = 0;
	gb_event ev = { g_v, NULL, direction, 0, 0, buf };
	int k = 0;

	gb_ode_reset(ode, 0, x0);
	gb_event_start(&ev, ode);
	while (k < 10 && gb_ode_step(ode, 100) == GB_OK) {
		if (gb_event_find(&ev, ode, &tc, xc) == 1) {
			double want = direction > 0 ? (2 * k + 1) * M_PI : 2 * (k + 1) * M_PI;

			emax = fmax(emax, fabs(tc - want));
			k++;
		}
	}
	printf("oscillator, direction %+d: %d crossings, max time error %.3g\n", direction, k, emax);
	GB_CHECK(k == 10, "ten crossings found");
	GB_CHECK(emax < 1e-12, "located to 1e-12 (%.3g)", emax);
	gb_ode_free(ode);
}

static int model_rhs(double t, const double *x, double *dx, void *p)
{
	gb_model_rhs(p, t, x, 0, dx);
	return 0;
}

static double g_bdot(double t, const double *x, void *ctx)
{
	(void)t; (void)ctx;
	return x[2];
}

static void check_model(void)
{
	gb_model m;
	gb_ode_system sys = { model_rhs, 3, &m, NULL, NULL };
	gb_ode_opts o = { .rtol = 1e-12, .atol = 1e-14 };
	gb_ode *ode;
	double x0[3] = { 1, 3, 0.1 }, buf[3], xc[3], tc, prev = 0.1;
	gb_event ev = { g_bdot, NULL, +1, 0, 0, buf };
	int found = 0, scanned = 0, bad = 0;

	gb_model_init_paper(&m);
	ode = gb_ode_new(&gb_stepper_dop853, &sys, &o, NULL);
	gb_ode_reset(ode, 0, x0);
	gb_event_start(&ev, ode);
	while (gb_ode_t(ode) < 200 && gb_ode_step(ode, 200) == GB_OK) {
		double ta = gb_ode_t_prev(ode), tb = gb_ode_t(ode), y[3];
		int j;

		/* independent count: upward sign changes on a scan of 50 points a step */
		for (j = 1; j <= 50; j++) {
			gb_ode_dense(ode, ta + (tb - ta) * j / 50, y);
			if (prev < 0 && y[2] >= 0)
				scanned++;
			prev = y[2];
		}
		if (gb_event_find(&ev, ode, &tc, xc) == 1) {
			double dx[3];

			gb_model_rhs(&m, tc, xc, 0, dx);
			if (!(fabs(xc[2]) <= 1e-10 && dx[2] >= 0))
				bad++;
			found++;
		}
	}
	printf("model, beta_dot = 0 upward: %d crossings (scan: %d)\n", found, scanned);
	GB_CHECK(found > 10 && found == scanned, "every crossing found (%d vs %d)", found, scanned);
	GB_CHECK(bad == 0, "beta_dot = 0 and rising at every crossing (%d bad)", bad);
	gb_ode_free(ode);
}

int main(void)
{
	check_oscillator(+1);
	check_oscillator(-1);
	check_model();
	return gb_test_done();
}
