/*
 * test_hard.c: numerical stability on the hard cases.
 *   1. Long horizon: 1e5 tau of RK4 with fixed steps: times are t0 + k h within each way
 *      to a stop (never running sums), every section time is exactly n T, no NaN.
 *   2. Chaos (gamma = 2.6, chaotic from (1, 3, 0): two runs at 1e-9 part after ~20 T):
 *      inside the predictability horizon (2 T) dopri5 and dop853 at rtol 1e-11 agree
 *      with a dop853 reference at 1e-13 to 1e-7 (measured 6e-8 and 1e-9: the flow
 *      amplifies local errors by ~1e4 over 2 T); far beyond it (1000 T) they give the same attractor
 *      statistics on the section: mean and spread of beta wrapped into (-pi, pi], to 0.1
 *      and 0.05 (the sampling error of each over 900 points is about 0.02 and 0.01).
 *   3. A square-wave torque of frequency 2000 and amplitude 0.2 (the paper's dither):
 *      every switch time is a step boundary (the switch count equals the number of
 *      switch times), and dopri5 at rtol 1e-10 equals RK4 with 8 steps per half period
 *      to 1e-8 on the section (RK4's error there is ~1e-12).
 *   4. Near-singular but valid inertia (a principal moment of 1e-4, min A(beta) about
 *      1e-4): no NaN, and the error control holds (with k1 = 0 the momentum p drifts
 *      less than 1e-8 over 10 T at rtol 1e-12); an invalid tensor is rejected before
 *      any step.
 *   5. Strong damping, k2 = 50: dopri5's stiffness test fires (15+ steps in a row held
 *      back by stability), and msbdf agrees with dopri5 to 1e-6 with far fewer RHS
 *      evaluations; at the paper's damping the test stays quiet.
 */
#include <math.h>
#include <string.h>

#include "core/simulate.h"
#include "tests/test.h"

static void spec_init(gb_simulate_spec *s, double periods, const gb_stepper_type *m,
		      double tol)
{
	memset(s, 0, sizeof *s);
	gb_model_init_paper(&s->model);
	s->initial[0] = 1;
	s->initial[1] = 3;
	s->initial[2] = 0;
	s->t_end = periods * gb_model_period(&s->model);
	s->method = m;
	s->ode.rtol = tol;
	s->ode.atol = tol * 1e-2;
	s->ode.h = tol;        /* used as the step by fixed-step methods */
	s->max_points = 2;
}

static double max_section_diff(const gb_simulate_result *a, const gb_simulate_result *b)
{
	double e = 0;
	size_t i;

	if (a->n_section != b->n_section)
		return INFINITY;
	for (i = 0; i < 3 * a->n_section; i++)
		e = fmax(e, fabs(a->section_x[i] - b->section_x[i]));
	return e;
}

static void check_long_horizon(void)
{
	gb_simulate_spec s;
	gb_simulate_result r;
	double T;
	size_t i;
	int finite = 1;

	spec_init(&s, 1, &gb_stepper_rk4, 0.05);
	s.t_end = 1e5;
	s.max_points = 1001;
	T = gb_model_period(&s.model);
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &r, NULL) == GB_OK, "1e5 tau of rk4");
	GB_CHECK(r.n_section == (size_t)floor(1e5 / T) + 1, "all %zu section points", r.n_section);
	for (i = 0; i < r.n_section; i++)
		if (r.section_t[i] != (double)i * T)
			break;
	GB_CHECK(i == r.n_section, "every section time is exactly n T (first miss %zu)", i);
	for (i = 0; i < 3 * r.n_section; i++)
		finite &= isfinite(r.section_x[i]);
	for (i = 0; i < 3 * r.n; i++)
		finite &= isfinite(r.x[i]);
	GB_CHECK(finite, "no NaN over 1e5 tau");
	GB_CHECK(r.t[r.n - 1] == 1e5 && r.t[500] == 500 * 100.0, "sample times exact");
	GB_CHECK(r.stats.stiff_steps == 0, "rk4 has no stiffness test");
	GB_CHECK(r.stats.h_max <= 0.05 && r.stats.h_min > 0.049, "steps %.6g..%.6g",
		 r.stats.h_min, r.stats.h_max);
	gb_simulate_result_clear(&r);
}

static void wrapped_stats(const gb_simulate_result *r, double *mean, double *sd)
{
	size_t i, n0 = r->n_section / 10, n = r->n_section - n0;
	double s = 0, s2 = 0;

	for (i = n0; i < r->n_section; i++) {
		double b = remainder(r->section_x[3 * i + 1], 2 * M_PI);

		s += b;
		s2 += b * b;
	}
	*mean = s / (double)n;
	*sd = sqrt(fmax(0, s2 / (double)n - *mean * *mean));
}

static void check_chaos(void)
{
	gb_simulate_spec s;
	gb_simulate_result ref, a, b;
	double ea, eb, ma, sa, mb, sb;

	spec_init(&s, 2, &gb_stepper_dop853, 1e-13);
	s.model.gamma = 2.6;
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &ref, NULL) == GB_OK, "reference");
	s.method = &gb_stepper_dopri5;
	s.ode.rtol = 1e-11;
	s.ode.atol = 1e-13;
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &a, NULL) == GB_OK, "dopri5");
	s.method = &gb_stepper_dop853;
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &b, NULL) == GB_OK, "dop853");
	ea = max_section_diff(&a, &ref);
	eb = max_section_diff(&b, &ref);
	printf("chaos inside the horizon (2 T): dopri5 %.3g, dop853 %.3g from the reference\n",
	       ea, eb);
	GB_CHECK(ea < 1e-7 && eb < 1e-7, "both within 1e-7 of the reference");
	gb_simulate_result_clear(&ref);
	gb_simulate_result_clear(&a);
	gb_simulate_result_clear(&b);

	spec_init(&s, 1000, &gb_stepper_dopri5, 1e-9);
	s.model.gamma = 2.6;
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &a, NULL) == GB_OK, "dopri5 1000 T");
	s.method = &gb_stepper_dop853;
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &b, NULL) == GB_OK, "dop853 1000 T");
	GB_CHECK(max_section_diff(&a, &b) > 1e-3, "the two runs have parted (chaos)");
	GB_CHECK(a.stats.stiff_run < GB_STIFF_RUN && b.stats.stiff_run < GB_STIFF_RUN,
		 "the paper's damping is not stiff (runs %lu, %lu)", a.stats.stiff_run,
		 b.stats.stiff_run);
	wrapped_stats(&a, &ma, &sa);
	wrapped_stats(&b, &mb, &sb);
	printf("chaos beyond the horizon: beta mean %.4f / %.4f, spread %.4f / %.4f\n",
	       ma, mb, sa, sb);
	GB_CHECK_ABS(ma, mb, 0.1, "same mean of beta on the attractor");
	GB_CHECK_ABS(sa, sb, 0.05, "same spread of beta on the attractor");
	gb_simulate_result_clear(&a);
	gb_simulate_result_clear(&b);
}

static void check_square_torque(void)
{
	gb_simulate_spec s;
	gb_simulate_result a, b;
	double e;
	unsigned long nswitch;

	spec_init(&s, 1, &gb_stepper_dopri5, 1e-10);
	s.t_end = 2 * gb_model_period(&s.model);
	s.torque.kind = GB_TORQUE_SQUARE;
	s.torque.amplitude = 0.2;
	s.torque.frequency = 2000;
	s.torque.t_on = 10.0;
	/* switches at t_on and t_on + k / 4000 up to t_end */
	nswitch = 1 + (unsigned long)floor((s.t_end - 10.0) * 4000);
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &a, NULL) == GB_OK, "dopri5 with dither");
	GB_CHECK(a.switches == nswitch, "every switch is a step boundary (%lu of %lu)",
		 a.switches, nswitch);
	GB_CHECK(a.stats.accepted >= nswitch, "at least one step per piece");
	s.method = &gb_stepper_rk4;
	s.ode.h = 1.0 / 4000 / 8;
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &b, NULL) == GB_OK, "rk4 with dither");
	GB_CHECK(b.switches == nswitch, "rk4 stepped onto every switch");
	e = max_section_diff(&a, &b);
	printf("square-wave torque: dopri5 vs fine rk4 on the section %.3g (%lu switches)\n", e,
	       a.switches);
	GB_CHECK(e < 1e-8, "adaptive equals fine fixed-step (%.3g)", e);
	gb_simulate_result_clear(&a);
	gb_simulate_result_clear(&b);
}

/*
 * A valid body with a tiny principal moment eps = 1e-4 about an axis in the x1 x2 plane
 * at 0.5 rad from x1, the others 1: [J] = I + (eps - 1) e e^T, e = (cos 0.5, sin 0.5, 0),
 * so J11 = 1 + (eps - 1) cos^2 0.5, J22 = 1 + (eps - 1) sin^2 0.5, J33 = 1 and
 * J12 = (1 - eps) cos 0.5 sin 0.5 (the minus sign of [J] makes it positive). A(beta)
 * then dips to about eps near beta = pi/2.
 */
static void check_near_singular(void)
{
	gb_simulate_spec s;
	gb_simulate_result r;
	gb_error err;
	double eps = 1e-4, c = cos(0.5), sn = sin(0.5);
	int finite = 1;
	size_t k;

	spec_init(&s, 10, &gb_stepper_dopri5, 1e-12);
	s.model.J11 = 1 + (eps - 1) * c * c;
	s.model.J22 = 1 + (eps - 1) * sn * sn;
	s.model.J33 = 1;
	s.model.J12 = (1 - eps) * c * sn;
	s.model.J13 = s.model.J23 = 0;
	s.model.k1 = 0;
	s.initial[1] = M_PI / 2;    /* start where A is smallest */
	GB_CHECK(gb_model_check(&s.model, &err) == GB_OK, "the thin body is valid: %s", err.msg);
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &r, &err) == GB_OK, "near-singular run: %s",
		 err.msg);
	for (k = 0; k < 3 * r.n_section; k++)
		finite &= isfinite(r.section_x[k]);
	printf("near-singular (min A = %.3g): p drift %.3g, %lu steps, %lu rejected\n",
	       gb_model_A_min(&s.model), r.p.max_rel, r.stats.accepted, r.stats.rejected);
	GB_CHECK(gb_model_A_min(&s.model) < 2e-4, "A(beta) does come close to 0");
	GB_CHECK(finite, "no NaN");
	GB_CHECK(r.p.max_rel < 1e-8, "error control holds: p drift %.3g", r.p.max_rel);
	gb_simulate_result_clear(&r);
	s.model.J12 = 1.0;          /* J11 J22 < J12^2: not positive definite */
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &r, &err) == GB_EINVAL && r.t == NULL,
		 "invalid inertia refused before stepping (%s)", err.msg);
}

static void check_stiff_damping(void)
{
	gb_simulate_spec s;
	gb_simulate_result a, b;
	double e;

	spec_init(&s, 2, &gb_stepper_dopri5, 1e-9);
	s.model.k2 = 50;
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &a, NULL) == GB_OK, "dopri5 at k2 = 50");
	s.method = &gb_stepper_msbdf;
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &b, NULL) == GB_OK, "msbdf at k2 = 50");
	e = max_section_diff(&a, &b);
	printf("k2 = 50: msbdf %lu evals, dopri5 %lu evals, difference %.3g\n", b.stats.nfe,
	       a.stats.nfe, e);
	GB_CHECK(e < 1e-6, "msbdf agrees with dopri5 (%.3g)", e);
	gb_simulate_result_clear(&b);
	/* At rtol 1e-9 accuracy, not stability, sets most steps (measured: 8 of 9681 flagged);
	 * at rtol 1e-6 stability does (3143 of 4427, a run of 1572), and the test says so. */
	s.method = &gb_stepper_dopri5;
	s.ode.rtol = 1e-6;
	s.ode.atol = 1e-8;
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &b, NULL) == GB_OK, "dopri5 at rtol 1e-6");
	GB_CHECK(b.stats.stiff_run >= GB_STIFF_RUN, "dopri5 detects the stiffness (run %lu)",
		 b.stats.stiff_run);
	GB_CHECK(b.stats.nfe * 2 < a.stats.nfe, "msbdf cheaper (%lu vs %lu)", b.stats.nfe,
		 a.stats.nfe);
	gb_simulate_result_clear(&a);
	gb_simulate_result_clear(&b);
}

int main(void)
{
	check_long_horizon();
	check_chaos();
	check_square_torque();
	check_near_singular();
	check_stiff_damping();
	return gb_test_done();
}
