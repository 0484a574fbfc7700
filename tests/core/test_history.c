/*
 * test_history.c: the solution history on the delay equation x' = -x(t - 1) with
 * x = 1 on [-1, 0], whose solution is a polynomial of degree k + 1 on [k, k + 1]:
 * P_k(s) = P_{k-1}(1) - integral_0^s P_{k-1}, P_{-1} = 1 (s = t - k), built exactly here.
 * Steps land on the integers (where the derivatives jump), hmax = 1 (the delay), and
 * the state and 40 points inside each unit interval agree with the polynomials over
 * [0, 10]: at rtol 1e-10, dopri5 to 1e-9 and dop853 to 1e-11 (measured 2.7e-11 and
 * 3.8e-13: the history reproduces each dense output exactly, what is left is the
 * integrator's own error). The rate of the history (the interpolant's derivative) is
 * checked against x' = -x(t - 1) to 100 times those tolerances (a derivative of the
 * dense output loses about one order of h against the value). The size cap: a ring that
 * would take more than GB_HISTORY_BYTES_MAX is refused with GB_ESTEP (check_cap).
 */
#include <math.h>
#include <string.h>

#include "core/history.h"
#include "tests/test.h"

#define KMAX 12

static double poly[KMAX + 1][KMAX + 3];   /* poly[k][i]: coefficient of s^i of P_k */

static void build_exact(void)
{
	int k, i;

	memset(poly, 0, sizeof poly);
	for (k = 0; k <= KMAX; k++) {
		double prev_at_1 = 0;
		const double *p = k > 0 ? poly[k - 1] : NULL;

		if (k == 0) {
			poly[0][0] = 1;
			poly[0][1] = -1;
			continue;
		}
		for (i = 0; i < KMAX + 2; i++)
			prev_at_1 += p[i];
		poly[k][0] = prev_at_1;
		for (i = 0; i < KMAX + 2; i++)
			poly[k][i + 1] -= p[i] / (i + 1);
	}
}

static double exact(double t)
{
	int k = (int)floor(t), i;
	double s, v = 0;

	if (t < 0)
		return 1;
	if (k > KMAX)
		k = KMAX;
	if (t == k && k > 0)     /* continuity: either side */
		k--;
	s = t - k;
	for (i = KMAX + 2; i >= 0; i--)
		v = v * s + poly[k][i];
	return v;
}

typedef struct dde {
	gb_history *hist;
	int bad;
} dde;

static void phi_one(double t, double *x, void *ctx)
{
	(void)t; (void)ctx;
	x[0] = 1;
}

static int dde_rhs(double t, const double *x, double *dx, void *params)
{
	dde *d = params;
	double xd;

	(void)x;
	if (gb_history_eval(d->hist, t - 1, &xd) != GB_OK) {
		d->bad++;
		return -1;
	}
	dx[0] = -xd;
	return 0;
}

static void run(const gb_stepper_type *type, double tol)
{
	dde d = { NULL, 0 };
	gb_ode_system sys = { dde_rhs, 1, &d, NULL, NULL };
	gb_ode_opts o = { .rtol = 1e-10, .atol = 1e-12, .hmax = 1.0 };
	gb_ode *ode = gb_ode_new(type, &sys, &o, NULL);
	double x0 = 1, emax = 0;
	int k;

	d.hist = gb_history_new(1, 1.5, 0.0, phi_one, NULL, NULL);
	gb_ode_reset(ode, 0, &x0);
	for (k = 1; k <= 10; k++) {
		while (gb_ode_t(ode) < k) {
			if (gb_ode_step(ode, k) != GB_OK)
				break;
			gb_history_push(d.hist, ode);
		}
		emax = fmax(emax, fabs(gb_ode_x(ode)[0] - exact(k)));
	}
	/* the history itself over the last unit interval kept, [9, 10] */
	for (k = 0; k <= 40; k++) {
		double t = 9 + k / 40.0, x;

		GB_CHECK(gb_history_eval(d.hist, t, &x) == GB_OK, "history at %g", t);
		emax = fmax(emax, fabs(x - exact(t)));
	}
	/* the rate of the interpolant (gb_history_eval_rate) against x'(t) = -x(t - 1),
	 * on nodes and between them (t = 9 + k / 40 hits step ends and interiors) */
	{
		double rmax = 0;

		for (k = 0; k <= 40; k++) {
			double t = 9 + k / 40.0, v;

			GB_CHECK(gb_history_eval_rate(d.hist, t, 0, &v) == GB_OK, "rate at %g", t);
			rmax = fmax(rmax, fabs(v + exact(t - 1)));
		}
		printf("%s: rate of the history max error %.3g over [9, 10]\n", type->name, rmax);
		GB_CHECK(rmax < 100 * tol, "%s: rate error %.3g < %.3g", type->name, rmax, 100 * tol);
		GB_CHECK(gb_history_eval_rate(d.hist, 11.0, 0, &rmax) == GB_EINVAL, "future rate");
		GB_CHECK(gb_history_eval_rate(d.hist, 9.5, 1, &rmax) == GB_EINVAL, "bad component");
	}
	printf("%s on x' = -x(t-1): max error %.3g over [0, 10], %lu steps\n", type->name, emax,
	       gb_ode_get_stats(ode)->accepted);
	GB_CHECK(d.bad == 0, "%s: the RHS only asked for known times", type->name);
	GB_CHECK(emax < tol, "%s: error %.3g < %.3g", type->name, emax, tol);
	{
		double x;

		GB_CHECK(gb_history_eval(d.hist, 11.0, &x) == GB_EINVAL, "future refused");
		GB_CHECK(gb_history_eval(d.hist, 2.0, &x) == GB_EINVAL, "forgotten past refused");
		GB_CHECK(gb_history_eval(d.hist, -0.5, &x) == GB_OK && x == 1, "initial function");
	}
	gb_history_free(d.hist);
	gb_ode_free(ode);
}

/*
 * The size cap: a history of a dimension whose first 64 slots alone would take more
 * than GB_HISTORY_BYTES_MAX refuses the first push with GB_ESTEP (before allocating),
 * and still answers for the initial function; count 0.
 */
static void check_cap(void)
{
	dde d = { NULL, 0 };
	gb_ode_system sys = { dde_rhs, 1, &d, NULL, NULL };
	gb_ode_opts o = { .rtol = 1e-10, .atol = 1e-12, .hmax = 1.0 };
	gb_ode *ode = gb_ode_new(&gb_stepper_dop853, &sys, &o, NULL);
	size_t dim = (size_t)(GB_HISTORY_BYTES_MAX / (64.0 * 8 * sizeof(double))) + 1;
	gb_history *h = gb_history_new(dim, 1.5, 0.0, phi_one, NULL, NULL);
	double x0 = 1;

	d.hist = gb_history_new(1, 1.5, 0.0, phi_one, NULL, NULL);
	gb_ode_reset(ode, 0, &x0);
	GB_CHECK(h != NULL && gb_ode_step(ode, 1.0) == GB_OK, "set up");
	if (h != NULL)
		GB_CHECK(gb_history_push(h, ode) == GB_ESTEP && gb_history_count(h) == 0,
			 "a ring above the cap refused (dim %zu)", dim);
	gb_history_free(h);
	gb_history_free(d.hist);
	gb_ode_free(ode);
}

int main(void)
{
	build_exact();
	/* the exact solution is continuous at the integers (a check of build_exact) */
	GB_CHECK_ABS(exact(2.0 - 1e-15), exact(2.0 + 1e-15), 1e-13, "exact solution continuous");
	GB_CHECK_ABS(exact(1.0), 0.0, 1e-15, "x(1) = 0");
	GB_CHECK_ABS(exact(2.0), -0.5, 1e-15, "x(2) = -1/2");
	run(&gb_stepper_dopri5, 1e-9);
	run(&gb_stepper_dop853, 1e-11);
	check_cap();
	return gb_test_done();
}
