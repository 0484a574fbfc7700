/*
 * test_taylor.c: the model's Taylor series (gb_model_series) and the taylor stepper.
 *   - order 1 of the series is the RHS (rel 1e-14); order 2 is half the total time
 *     derivative of f along the solution, by central differences (rel 1e-6);
 *   - the series summed over a short step against dop853 at rtol 1e-14 (abs 1e-12);
 *   - invariants: energy with k1 = k2 = gamma = 0 and momentum with k1 = 0 over 100 T at
 *     rtol 1e-12 (relative drift 1e-9 bound: the local tolerance accumulated; measured 1.1e-11 for energy, 1.2e-10 for momentum),
 *     and energy at rtol 1e-8 (bound 1e-5, measured 1.5e-6);
 *   - agreement with dop853 at rtol 1e-12 on the periodic case (gamma 2.9 from (1, 3, 0))
 *     within 1e-9 on the section points over 20 T, through gb_simulate_run, and on the
 *     dense samples within 5e-9 (dop853's dense output is of order 7: most of the 2.0e-9 is
 *     dop853's, since taylor against dop853 at 1e-14 differs by 3.7e-10, bound 1e-9);
 *   - section times are exactly n T; dense output inside a step against dop853's;
 *   - the periodic control torque's series (simulate) against dop853;
 *   - an analysis without a series refuses the method.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/model.h"
#include "core/ode.h"
#include "core/simulate.h"
#include "tests/test.h"

static int model_rhs(double t, const double *x, double *dx, void *p)
{
	gb_model_rhs(p, t, x, 0, dx);
	return 0;
}

static int model_series(double t, const double *x, int order, double *coef, void *p)
{
	gb_model_series(p, t, x, NULL, order, coef);
	return 0;
}

static void check_series(void)
{
	gb_model m;
	double x[3] = { 0.7, 2.1, -0.4 }, t = 3.3, c[3 * 21], f[3], fp[3], fm[3], xp[3], xm[3];
	double e = 1e-4, x1[3], y[3];
	int i, k;

	gb_model_init_paper(&m);
	gb_model_series(&m, t, x, NULL, 20, c);
	gb_model_rhs(&m, t, x, 0, f);
	for (i = 0; i < 3; i++) {
		GB_CHECK_REL(c[i], x[i], 0, "series order 0, component %d", i);
		GB_CHECK_REL(c[3 + i], f[i], 1e-14, "series order 1 = f, component %d", i);
		xp[i] = x[i] + e * f[i];
		xm[i] = x[i] - e * f[i];
	}
	gb_model_rhs(&m, t + e, xp, 0, fp);
	gb_model_rhs(&m, t - e, xm, 0, fm);
	for (i = 0; i < 3; i++)
		GB_CHECK_REL(2 * c[6 + i], (fp[i] - fm[i]) / (2 * e), 1e-6,
			     "series order 2 = f'/2 by differences, component %d", i);
	/* the series summed at h = 0.05 against dop853 at 1e-14 */
	{
		gb_ode_system sys = { model_rhs, 3, &m, NULL, NULL };
		gb_ode_opts o = { 1e-14, 1e-14, 0, 0, 0 };
		gb_ode *ode = gb_ode_new(&gb_stepper_dop853, &sys, &o, NULL);
		double h = 0.05;

		GB_CHECK(ode != NULL, "dop853 driver");
		if (ode == NULL)
			return;
		gb_ode_reset(ode, t, x);
		while (gb_ode_t(ode) < t + h)
			gb_ode_step(ode, t + h);
		memcpy(y, gb_ode_x(ode), sizeof y);
		gb_ode_free(ode);
		for (i = 0; i < 3; i++) {
			double s = 0;

			for (k = 20; k >= 0; k--)
				s = s * h + c[3 * k + i];
			x1[i] = s;
			GB_CHECK_ABS(x1[i], y[i], 1e-12, "series sum at h = 0.05, component %d", i);
		}
	}
}

/* Integrate with stops every `stop` to t1; returns the worst relative drift of inv. */
static double drift(const gb_model *m, double (*inv)(const gb_model *, const double *),
		    double rtol, double t1, double stop, int *landed)
{
	gb_ode_system sys = { model_rhs, 3, (void *)m, NULL, model_series };
	gb_ode_opts o = { rtol, rtol, 0, 0, 0 };
	gb_ode *ode = gb_ode_new(&gb_stepper_taylor, &sys, &o, NULL);
	double x0[3] = { 1, 3, 0 }, i0, worst = 0, next = stop;

	*landed = 1;
	if (ode == NULL)
		return INFINITY;
	gb_ode_reset(ode, 0, x0);
	i0 = inv(m, x0);
	while (gb_ode_t(ode) < t1) {
		if (gb_ode_step(ode, next) != GB_OK) {
			worst = INFINITY;
			break;
		}
		worst = fmax(worst, fabs(inv(m, gb_ode_x(ode)) - i0) / fabs(i0));
		if (gb_ode_t(ode) == next)
			next = stop * (round(next / stop) + 1);
		else if (gb_ode_t(ode) > next)
			*landed = 0;
	}
	gb_ode_free(ode);
	return worst;
}

static void check_invariants(void)
{
	gb_model m;
	double T, d;
	int landed;

	gb_model_init_paper(&m);
	m.k1 = m.k2 = m.gamma = 0;
	T = gb_model_period(&m);
	d = drift(&m, gb_model_energy, 1e-12, 100 * T, T, &landed);
	GB_CHECK(d <= 1e-9, "energy drift over 100 T at rtol 1e-12: %.3g", d);
	GB_CHECK(landed, "energy run landed on every n T");
	printf("energy drift over 100 T (rtol 1e-12): %.3g\n", d);
	d = drift(&m, gb_model_energy, 1e-8, 100 * T, T, &landed);
	GB_CHECK(d <= 1e-5, "energy drift over 100 T at rtol 1e-8: %.3g", d);
	printf("energy drift over 100 T (rtol 1e-8): %.3g\n", d);
	gb_model_init_paper(&m);
	m.k1 = 0;
	d = drift(&m, gb_model_momentum, 1e-12, 100 * T, T, &landed);
	GB_CHECK(d <= 1e-9, "momentum drift over 100 T (k1 = 0, gamma 2.7): %.3g", d);
	printf("momentum drift over 100 T (rtol 1e-12): %.3g\n", d);
}

static gb_status sim(const gb_stepper_type *meth, double gamma, double rtol, double periods,
		     const gb_torque *q, gb_simulate_result *res)
{
	gb_simulate_spec s;
	gb_error err;

	memset(&s, 0, sizeof s);
	memset(res, 0, sizeof *res);
	gb_model_init_paper(&s.model);
	s.model.gamma = gamma;
	s.initial[0] = 1;
	s.initial[1] = 3;
	s.initial[2] = 0;
	s.t_end = periods * gb_model_period(&s.model);
	s.method = meth;
	s.ode.rtol = rtol;
	s.ode.atol = rtol;
	s.max_points = 1001;
	if (q != NULL)
		s.torque = *q;
	return gb_simulate_run(&s, NULL, NULL, res, &err);
}

static void compare(const char *what, double gamma, const gb_torque *q, double tol,
		    double ref_rtol, double dense_tol)
{
	gb_simulate_result a, b;
	double T, worst = 0, worst_s = 0;
	size_t n, i;

	GB_CHECK(sim(&gb_stepper_taylor, gamma, 1e-12, 20, q, &a) == GB_OK, "%s: taylor run", what);
	GB_CHECK(sim(&gb_stepper_dop853, gamma, ref_rtol, 20, q, &b) == GB_OK, "%s: dop853 run", what);
	GB_CHECK(a.n_section == b.n_section && a.n_section >= 20, "%s: section points %zu, %zu",
		 what, a.n_section, b.n_section);
	GB_CHECK(a.n == b.n, "%s: samples %zu, %zu", what, a.n, b.n);
	T = 2 * M_PI / 0.12;
	n = a.n_section < b.n_section ? a.n_section : b.n_section;
	for (i = 0; i < n; i++) {
		int k;

		GB_CHECK(a.section_t[i] == b.section_t[i], "%s: section time %zu", what, i);
		GB_CHECK_REL(a.section_t[i], round(a.section_t[i] / T) * T, 1e-15,
			     "%s: section time %zu is n T", what, i);
		for (k = 0; k < 3; k++)
			worst = fmax(worst, fabs(a.section_x[3 * i + k] - b.section_x[3 * i + k]));
	}
	n = a.n < b.n ? a.n : b.n;
	for (i = 0; i < 3 * n; i++)
		worst_s = fmax(worst_s, fabs(a.x[i] - b.x[i]));
	GB_CHECK(worst <= tol, "%s: taylor - dop853 on the section over 20 T: %.3g", what, worst);
	GB_CHECK(worst_s <= dense_tol, "%s: taylor - dop853 on the dense samples: %.3g", what, worst_s);
	printf("%s: section difference %.3g, dense samples %.3g (taylor %lu steps, dop853 %lu)\n",
	       what, worst, worst_s, a.stats.accepted, b.stats.accepted);
	gb_simulate_result_clear(&a);
	gb_simulate_result_clear(&b);
}

static void check_refused(void)
{
	gb_model m;
	gb_ode_system sys = { model_rhs, 3, &m, NULL, NULL };
	gb_ode_opts o = { 1e-8, 1e-8, 0, 0, 0 };
	gb_error err;
	gb_ode *ode;

	gb_model_init_paper(&m);
	memset(&err, 0, sizeof err);
	ode = gb_ode_new(&gb_stepper_taylor, &sys, &o, &err);
	GB_CHECK(ode == NULL && err.code == GB_EINVAL, "taylor without a series is refused");
	gb_ode_free(ode);
	GB_CHECK(gb_stepper_find("taylor") == &gb_stepper_taylor, "taylor is in the list");
}

int main(void)
{
	gb_torque q;

	check_series();
	check_invariants();
	compare("periodic gamma 2.9", 2.9, NULL, 1e-9, 1e-12, 5e-9);
	compare("periodic gamma 2.9, reference dop853 at 1e-14", 2.9, NULL, 1e-9, 1e-14, 1e-9);
	memset(&q, 0, sizeof q);
	q.kind = GB_TORQUE_PERIODIC;
	q.amplitude = 0.3;
	q.omega = 0.5;
	compare("periodic torque 0.3 sin(0.5 tau), gamma 2.9", 2.9, &q, 1e-9, 1e-12, 5e-9);
	check_refused();
	return gb_test_done();
}
