/*
 * test_section.c: the section, its period and the Floquet multipliers, checked against
 * each other and across integrators:
 *   - period detection on synthetic points (exact periods 1, 2, 4; rotating orbits with
 *     beta advancing 2 pi per period; a non-periodic sequence gives 0);
 *   - at gamma = 2.9 (period 1, rotating: winding -1) and gamma = 2.7 (period 2) from
 *     (1, 3, 0) after 300 periods: the orbit found on the section closes after p T
 *     (defect below 1e-6, the detection tolerance) and its Floquet multipliers are all
 *     inside the unit circle (a stable orbit, as the convergence that found it implies;
 *     the two smallest, 1e-8 and below, are resolved only to eps |mu_1|, so no product
 *     identity is checked here: test_lyapunov checks the exponents against ln |mu| / T);
 *   - the classification (period and winding) is the same with dop853 at rtol 1e-9 and
 *     dopri5 at rtol 1e-11 at five values of gamma.
 */
#include <math.h>
#include <string.h>

#include "core/floquet.h"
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

static void run(double gamma, const gb_stepper_type *m, double rtol, gb_section_result *r)
{
	gb_section_spec s;
	gb_error err;

	memset(&s, 0, sizeof s);
	gb_model_init_paper(&s.model);
	s.model.gamma = gamma;
	s.initial[0] = 1;
	s.initial[1] = 3;
	s.transient_periods = 300;
	s.sample_periods = 64;
	s.method = m;
	s.ode.rtol = rtol;
	s.ode.atol = rtol / 100;
	GB_CHECK(gb_section_run(&s, NULL, NULL, r, &err) == GB_OK, "section at %g: %s", gamma,
		 err.msg);
}

static void check_floquet(double gamma, int want_period, double want_winding)
{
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

static void check_two_integrators(void)
{
	const double g[5] = { 2.55, 2.65, 2.7, 2.9, 3.05 };
	int i;

	for (i = 0; i < 5; i++) {
		gb_section_result a, b;

		run(g[i], &gb_stepper_dop853, 1e-9, &a);
		run(g[i], &gb_stepper_dopri5, 1e-11, &b);
		GB_CHECK(a.period == b.period, "gamma %g: same period with two integrators "
			 "(%d, %d)", g[i], a.period, b.period);
		if (a.period > 0)
			GB_CHECK_ABS(a.winding, b.winding, 1e-9, "gamma %g: same winding", g[i]);
		gb_section_result_clear(&a);
		gb_section_result_clear(&b);
	}
}

int main(void)
{
	check_synthetic();
	check_floquet(2.9, 1, -1.0);
	check_floquet(2.7, 2, 0.0);
	check_two_integrators();
	return gb_test_done();
}
