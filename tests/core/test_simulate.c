/*
 * test_simulate.c: the simulate analysis.
 *   - invariants: with k1 = 0 the momentum p is conserved exactly by the flow (MODEL.md),
 *     so its drift over 100 T at rtol 1e-12 measures the integrator: 1e-9 relative (an
 *     independent Dormand-Prince 5(4) reaches about 2e-10); with k1 = k2 = gamma = 0, E
 *     likewise;
 *   - dopri5 (rtol 1e-12) and RK4 with h = T/16000 agree on the section points of the
 *     periodic gamma = 2.7 orbit to 1e-8 (RK4's error at that step is ~1e-10);
 *   - structure: section times are exactly n T, samples evenly spaced from transient
 *     to t_end, max_points of them; a dense sample equals a run stopped at that time;
 *   - cancellation returns GB_ECANCELED and leaves nothing to free.
 */
#include <math.h>
#include <string.h>

#include "core/simulate.h"
#include "tests/test.h"

static void spec_init(gb_simulate_spec *s, double periods)
{
	memset(s, 0, sizeof *s);
	gb_model_init_paper(&s->model);
	s->initial[0] = 1;
	s->initial[1] = 3;
	s->initial[2] = 0;
	s->t_end = periods * gb_model_period(&s->model);
	s->method = &gb_stepper_dopri5;
	s->ode.rtol = 1e-12;
	s->ode.atol = 1e-14;
	s->max_points = 100;
}

static void check_invariants(void)
{
	gb_simulate_spec s;
	gb_simulate_result r;
	gb_error err;

	spec_init(&s, 100);
	s.model.k1 = 0;
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &r, &err) == GB_OK, "k1 = 0 run: %s", err.msg);
	GB_CHECK(r.p.applies && !r.E.applies, "p applies, E does not");
	printf("p drift over 100 T (k1 = 0, rtol 1e-12): %.3g relative, %lu steps\n",
	       r.p.max_rel, r.stats.accepted);
	GB_CHECK(r.p.max_rel < 1e-9, "p conserved to 1e-9 (got %.3g)", r.p.max_rel);
	gb_simulate_result_clear(&r);

	spec_init(&s, 100);
	s.model.k1 = s.model.k2 = s.model.gamma = 0;
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &r, &err) == GB_OK, "free run: %s", err.msg);
	GB_CHECK(r.p.applies && r.E.applies, "p and E apply");
	printf("E drift over 100 T (conservative, rtol 1e-12): %.3g relative\n", r.E.max_rel);
	GB_CHECK(r.E.max_rel < 1e-9, "E conserved to 1e-9 (got %.3g)", r.E.max_rel);
	GB_CHECK(r.p.max_rel < 1e-9, "p conserved to 1e-9 (got %.3g)", r.p.max_rel);
	gb_simulate_result_clear(&r);
}

static void check_rk4_agrees(void)
{
	gb_simulate_spec s;
	gb_simulate_result a, b;
	double emax = 0;
	size_t i;

	spec_init(&s, 20);
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &a, NULL) == GB_OK, "dopri5 run");
	s.method = &gb_stepper_rk4;
	s.ode.h = gb_model_period(&s.model) / 16000;
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &b, NULL) == GB_OK, "rk4 run");
	GB_CHECK(a.n_section == 21 && b.n_section == 21, "21 section points over 20 T (n = 0..20)");
	for (i = 0; i < 3 * a.n_section && i < 3 * b.n_section; i++)
		emax = fmax(emax, fabs(a.section_x[i] - b.section_x[i]));
	printf("dopri5 vs rk4 (h = T/16000) on the section over 20 T: %.3g\n", emax);
	GB_CHECK(emax < 1e-8, "dopri5 and a fine rk4 agree to 1e-8 (got %.3g)", emax);
	GB_CHECK_REL(b.h_used, gb_model_period(&s.model) / 16000, 1e-12, "rk4 step used");
	gb_simulate_result_clear(&a);
	gb_simulate_result_clear(&b);
}

static void check_structure(void)
{
	gb_simulate_spec s;
	gb_simulate_result r, q;
	double T, ts;
	size_t i;

	spec_init(&s, 20);
	T = gb_model_period(&s.model);
	s.transient = 5 * T + 1.0;     /* sections from n = 6 */
	s.max_points = 777;
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &r, NULL) == GB_OK, "run");
	GB_CHECK(r.n == 777, "max_points samples (%zu)", r.n);
	GB_CHECK(r.t[0] == s.transient && r.t[r.n - 1] == s.t_end, "samples span [transient, t_end]");
	for (i = 1; i < r.n; i++)
		GB_CHECK_ABS(r.t[i] - r.t[i - 1], (s.t_end - s.transient) / 776, 1e-9,
			     "even spacing at %zu", i);
	GB_CHECK(r.n_section == 15, "section n = 6..20 (%zu points)", r.n_section);
	for (i = 0; i < r.n_section; i++)
		GB_CHECK(r.section_t[i] == (double)(i + 6) * T, "section time %zu is exactly n T", i);
	/* A dense sample against a run stopped there (the dense error is far below 1e-9). */
	ts = r.t[400];
	spec_init(&s, 20);
	s.t_end = ts;
	s.max_points = 2;
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &q, NULL) == GB_OK, "run to a sample time");
	for (i = 0; i < 3; i++)
		GB_CHECK_ABS(r.x[3 * 400 + i], q.x[3 + i], 1e-9, "dense sample component %zu", i);
	gb_simulate_result_clear(&r);
	gb_simulate_result_clear(&q);
}

static int cancel_at_once(double f, void *ctx)
{
	(*(int *)ctx)++;
	return 1;
}

static void check_cancel(void)
{
	gb_simulate_spec s;
	gb_simulate_result r;
	gb_error err;
	int calls = 0;

	spec_init(&s, 2000);
	s.method = &gb_stepper_rk4;
	s.ode.h = 1e-3;
	GB_CHECK(gb_simulate_run(&s, cancel_at_once, &calls, &r, &err) == GB_ECANCELED,
		 "cancelled");
	GB_CHECK(calls == 1 && r.t == NULL && r.n == 0, "one call, nothing left to free");
	gb_simulate_result_clear(&r);
	s.model.J11 = 0.01;
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &r, &err) == GB_EINVAL &&
		 strcmp(err.field, "model") == 0, "invalid body refused before running");
}

int main(void)
{
	check_invariants();
	check_rk4_agrees();
	check_structure();
	check_cancel();
	return gb_test_done();
}
