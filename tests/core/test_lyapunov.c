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
#include "core/simulate.h"
#include "tests/test.h"

static void lyap_align(double gamma, double rtol, long periods, long align,
		       gb_lyapunov_result *r)
{
	gb_lyapunov_spec s;
	gb_error err;

	memset(&s, 0, sizeof s);
	gb_model_init_paper(&s.model);
	s.model.gamma = gamma;
	s.initial[0] = 1;
	s.initial[1] = 3;
	s.transient_periods = 300;
	s.align_periods = align;
	s.periods = periods;
	s.method = &gb_stepper_dop853;
	s.ode.rtol = rtol;
	s.ode.atol = rtol / 100;
	GB_CHECK(gb_lyapunov_run(&s, NULL, NULL, r, &err) == GB_OK, "lyapunov at %g: %s", gamma,
		 err.msg);
	printf("gamma %.2f rtol %.0e align %ld: %+.12f (%.1e, bias %+.1e) %+.12f (%.1e, bias "
	       "%+.1e) %+.12f (%.1e, bias %+.1e), sum %.8f, div %.8f, winding %+.3f, %lu "
	       "evals\n", gamma, rtol, align, r->exponents[0], r->error[0], r->bias[0],
	       r->exponents[1], r->error[1], r->bias[1], r->exponents[2], r->error[2],
	       r->bias[2], r->sum, r->divergence, r->winding, r->stats.nfe);
	GB_CHECK_ABS(r->sum, r->divergence, 1e-6, "sum rule at %g", gamma);
}

static void lyap(double gamma, double rtol, long periods, gb_lyapunov_result *r)
{
	lyap_align(gamma, rtol, periods, 10, r);
}

/*
 * The Floquet exponents ln|mu_i| / T of the orbit through x0 at tau = t0, largest first:
 * the two largest from the monodromy at rtol; the smallest from Liouville's formula,
 * ln|mu_1 mu_2 mu_3| = int_t0^t0+T trace J dt (its multiplier, 7e-13 here, is lost in
 * the eigenvalue solver next to the largest, 0.38, and det Phi to cancellation), the
 * integral by Simpson's rule over 20001 dense samples of a simulate run at rtol.
 */
static void floquet_exponents(const gb_model *m, const double x0[3], double t0, double rtol,
			      double fx[3])
{
	gb_ode_opts o = { .rtol = rtol, .atol = rtol / 100 };
	gb_floquet_result f;
	gb_simulate_spec ss;
	gb_simulate_result sr;
	double T = gb_model_period(m), trace = 0;
	size_t k;
	int i;

	GB_CHECK(gb_floquet_run(m, NULL, x0, t0, T, &gb_stepper_dop853, &o, &f, NULL) == GB_OK,
		 "monodromy at rtol %g", rtol);
	for (i = 0; i < 2; i++)
		fx[i] = log(hypot(f.mult[i][0], f.mult[i][1])) / T;
	/* The orbit over [0, T] from x0: phase 0, as at t0 = n T. */
	memset(&ss, 0, sizeof ss);
	ss.model = *m;
	memcpy(ss.initial, x0, sizeof ss.initial);
	ss.t_end = T;
	ss.method = &gb_stepper_dop853;
	ss.ode = o;
	ss.max_points = 20001;
	GB_CHECK(gb_simulate_run(&ss, NULL, NULL, &sr, NULL) == GB_OK, "the orbit at rtol %g",
		 rtol);
	for (k = 0; k < sr.n; k++) {
		double J[9];

		gb_model_jacobian(m, sr.t[k], sr.x + 3 * k, 0, J, NULL);
		trace += (k == 0 || k == sr.n - 1 ? 1 : k % 2 ? 4 : 2) * (J[0] + J[4] + J[8]);
	}
	trace *= T / (double)(sr.n - 1) / 3;
	fx[2] = trace / T - fx[0] - fx[1];
	gb_simulate_result_clear(&sr);
}

static void check_periodic(void)
{
	gb_lyapunov_result r, r2, r0;
	gb_section_result sec;
	gb_section_spec ss;
	double T, fa[3], fb[3];
	int i;

	lyap(2.9, 1e-11, 200, &r);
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
	floquet_exponents(&ss.model, sec.end, 307 * T, 1e-12, fa);
	floquet_exponents(&ss.model, sec.end, 307 * T, 1e-10, fb);
	for (i = 0; i < 3; i++) {
		double df = fabs(fa[i] - fb[i]), tol = 3 * r.error[i] + fabs(r.bias[i]) + df;

		printf("exponent %d: QR %+.13f (error %.1e, bias %+.1e), Floquet %+.13f (%.1e "
		       "between rtol 1e-12 and 1e-10): difference %.1e, allowed %.1e\n", i,
		       r.exponents[i], r.error[i], r.bias[i], fa[i], df,
		       fabs(r.exponents[i] - fa[i]), tol);
		GB_CHECK_ABS(r.exponents[i], fa[i], tol, "exponent %d = ln|mu| / T within 3 errors "
			     "+ |bias| + the Floquet exponent's own spread", i);
		GB_CHECK(r.error[i] < 1e-9 && fabs(r.bias[i]) < 1e-9, "aligned: no start-up in "
			 "the error (%.2g) or the bias (%.2g) of exponent %d", r.error[i],
			 r.bias[i], i);
	}
	GB_CHECK(r.exponents[0] < 0, "a stable periodic orbit has no positive exponent");
	/* Without the alignment the start-up shows in the bias, and the bias accounts for
	 * the distance to the Floquet exponents. */
	lyap_align(2.9, 1e-11, 200, 0, &r0);
	for (i = 0; i < 3; i++) {
		double d = r0.exponents[i] - fa[i];

		printf("exponent %d unaligned: distance %+.2e, bias %+.2e, error %.1e\n", i, d,
		       r0.bias[i], r0.error[i]);
		GB_CHECK_REL(r0.bias[i], d, 0.1, "unaligned exponent %d: the bias estimate is the "
			     "distance to the Floquet exponent within 10 %%", i);
	}
	lyap(2.9, 1e-9, 200, &r2);
	for (i = 0; i < 3; i++)
		GB_CHECK_ABS(r.exponents[i], r2.exponents[i], 3 * (r.error[i] + r2.error[i]) + 1e-9,
			     "exponent %d the same at rtol 1e-11 and 1e-9 within 1e-9", i);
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
