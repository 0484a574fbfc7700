/*
 * test_lyapunov.c: the QR Lyapunov spectrum against independent references.
 *   - Periodic orbit (gamma = 2.9, period 1 from (1, 3, 0)): the exponents equal
 *     ln |mu_i| / T of the Floquet multipliers of the orbit (monodromy over one period
 *     from its section point, dop853 at rtol 1e-12), within 3 standard errors or 2e-4,
 *     and the largest is negative, as a stable period-1 orbit requires.
 *   - Chaos (gamma = 2.6, no period on the section): the largest exponent is positive
 *     by more than 3 standard errors.
 *   - Sum rule: the sum equals the time mean of trace J integrated separately, 1e-6.
 *   - Tolerances: rtol 1e-9 and 1e-11 give the same spectrum within 3 errors + 1e-4.
 */
#include <math.h>
#include <string.h>

#include "core/floquet.h"
#include "core/lyapunov.h"
#include "core/section.h"
#include "tests/test.h"

static void lyap(double gamma, double rtol, long periods, gb_lyapunov_result *r)
{
	gb_lyapunov_spec s;
	gb_error err;

	memset(&s, 0, sizeof s);
	gb_model_init_paper(&s.model);
	s.model.gamma = gamma;
	s.initial[0] = 1;
	s.initial[1] = 3;
	s.transient_periods = 300;
	s.periods = periods;
	s.method = &gb_stepper_dop853;
	s.ode.rtol = rtol;
	s.ode.atol = rtol / 100;
	GB_CHECK(gb_lyapunov_run(&s, NULL, NULL, r, &err) == GB_OK, "lyapunov at %g: %s", gamma,
		 err.msg);
	printf("gamma %.2f rtol %.0e: %+.5f (%.1e) %+.5f (%.1e) %+.5f (%.1e), sum %.8f, "
	       "div %.8f, winding %+.3f, %lu evals\n", gamma, rtol, r->exponents[0], r->error[0],
	       r->exponents[1], r->error[1], r->exponents[2], r->error[2], r->sum,
	       r->divergence, r->winding, r->stats.nfe);
	GB_CHECK_ABS(r->sum, r->divergence, 1e-6, "sum rule at %g", gamma);
}

static void check_periodic(void)
{
	gb_lyapunov_result r, r2;
	gb_section_result sec;
	gb_section_spec ss;
	gb_floquet_result f;
	gb_ode_opts o = { .rtol = 1e-12, .atol = 1e-14 };
	double T;
	int i;

	lyap(2.9, 1e-9, 200, &r);
	memset(&ss, 0, sizeof ss);
	gb_model_init_paper(&ss.model);
	ss.model.gamma = 2.9;
	ss.initial[0] = 1;
	ss.initial[1] = 3;
	ss.transient_periods = 300;
	ss.sample_periods = 8;
	ss.method = &gb_stepper_dop853;
	ss.ode.rtol = 1e-11;
	ss.ode.atol = 1e-13;
	GB_CHECK(gb_section_run(&ss, NULL, NULL, &sec, NULL) == GB_OK && sec.period == 1,
		 "gamma 2.9 is period 1");
	T = gb_model_period(&ss.model);
	GB_CHECK(gb_floquet_run(&ss.model, NULL, sec.end, 307 * T, T, &gb_stepper_dop853, &o, &f,
				NULL) == GB_OK, "monodromy");
	for (i = 0; i < 3; i++) {
		double want = log(hypot(f.mult[i][0], f.mult[i][1])) / T;

		GB_CHECK_ABS(r.exponents[i], want, fmax(3 * r.error[i], 2e-4),
			     "exponent %d = ln|mu| / T", i);
	}
	GB_CHECK(r.exponents[0] < 0, "a stable periodic orbit has no positive exponent");
	lyap(2.9, 1e-11, 200, &r2);
	for (i = 0; i < 3; i++)
		GB_CHECK_ABS(r.exponents[i], r2.exponents[i], 3 * (r.error[i] + r2.error[i]) + 1e-4,
			     "exponent %d the same at two tolerances", i);
	GB_CHECK_ABS(r.winding, -1.0, 1e-9, "rotating: winding -1");
	gb_section_result_clear(&sec);
}

static void check_chaos(void)
{
	gb_lyapunov_result r;

	lyap(2.6, 1e-9, 400, &r);
	GB_CHECK(r.exponents[0] > 3 * r.error[0], "positive largest exponent at 2.6: %.4g +- %.2g",
		 r.exponents[0], r.error[0]);
}

int main(void)
{
	check_periodic();
	check_chaos();
	return gb_test_done();
}
