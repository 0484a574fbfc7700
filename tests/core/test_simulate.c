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
 *   - cancellation returns GB_ECANCELED and leaves nothing to free;
 *   - the predictability horizon of a saturated chaotic run (the dashboard's fig8-chaos
 *     preset: gamma 3.07 from R+, 812 T, dop853 rtol 1e-9, prefix estimate, whose error
 *     saturates before the prefix sees exponential growth): flagged, at the first
 *     section where the error to an independent rk8pd run at rtol 1e-12 exceeds 0.1 rad
 *     (within 2 T), and the same with or without the transient;
 *   - the error mode's pick (taylor up to 1e-3, dop853 above) and the method the run uses;
 *   - the error mode on a chaotic run (gamma 2.6 from (1, 3, 0), error 1e-8): at 15 T,
 *     where independent runs (dop853 and rk8pd at rtol 1e-13) agree to 1e-9, the target
 *     is met and the estimate covers the distance to both; at 20 T and 25 T, where the
 *     independent runs scatter by 4e-9 and 4e-6 (roundoff amplified by exp(lambda t)),
 *     the target is not claimed unless the estimate covers both distances;
 *   - the error mode's start tolerance (GB_SIMULATE_START_RATIO): on the bench's periodic
 *     case (gamma 2.7, 20 T) at errors 1e-6, 1e-8, 1e-10 and its chaotic one (2.6, 2 T)
 *     at 1e-6, 1e-7, 1e-8, from (1, 3, 0), the first run meets the request (one run,
 *     met), and the error it achieved, against dop853 at rtol 1e-13 on the section
 *     points, is within the request (measured 0.02-0.35 of it; at the former start
 *     error / 10 the chaotic case took 2 or 3 runs, its first run 2-10 times off).
 */
#include <math.h>
#include <stdlib.h>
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

/* The max over the shared section points of the component-wise distance. */
static double section_dist(const gb_simulate_result *a, const gb_simulate_result *b,
			   size_t from, size_t to)
{
	double d = 0;
	size_t i;

	for (i = 3 * from; i < 3 * to && i < 3 * a->n_section && i < 3 * b->n_section; i++)
		d = fmax(d, fabs(a->section_x[i] - b->section_x[i]));
	return d;
}

static void chaos_init(gb_simulate_spec *s, double gamma, const double x0[3], double periods)
{
	spec_init(s, periods);
	s->model.gamma = gamma;
	memcpy(s->initial, x0, sizeof s->initial);
	s->max_points = 2;
}

static void check_horizon_saturated(void)
{
	static const double rplus[3] = { 0.048136916199, 0.183213636404, 0.133947413728 };
	gb_simulate_spec s;
	gb_simulate_result r, r0, ref;
	double T, h;
	size_t n, first = 0;

	chaos_init(&s, 3.07, rplus, 812);
	T = gb_model_period(&s.model);
	s.transient = 300 * T;
	s.method = &gb_stepper_dop853;
	s.ode.rtol = 1e-9;
	s.ode.atol = 1e-11;
	s.estimate = GB_ESTIMATE_PREFIX;
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &r, NULL) == GB_OK, "fig8-chaos run");
	h = r.global.horizon;
	printf("fig8-chaos: measured %.3g over [0, %.0f T] (linear growth), horizon %.6g T "
	       "(kind %d), estimate %.3g\n", r.global.prefix, r.global.t_prefix / T, h / T,
	       r.global.horizon_kind, r.global.value);
	GB_CHECK(r.global.prefix > GB_HORIZON_ERROR && !r.global.exponential,
		 "saturated error (%.3g) without exponential growth over the prefix",
		 r.global.prefix);
	GB_CHECK(isfinite(h) && h <= r.global.t_prefix && r.global.horizon_kind == GB_HORIZON_AT,
		 "horizon at a measured section time inside the prefix (%.6g T)", h / T);
	GB_CHECK_ABS(h / T, round(h / T), 1e-9, "the horizon is a section time");
	/* The same steps without the transient, all sections kept: the same horizon; and
	 * against an independent run, the error first exceeds 0.1 rad there. The full
	 * estimate over the prefix compares the same points. */
	s.transient = 0;
	s.t_end = r.global.t_prefix;
	s.estimate = GB_ESTIMATE_FULL;
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &r0, NULL) == GB_OK, "run from 0");
	GB_CHECK(r0.global.horizon == h, "horizon %.6g T without the transient (%.6g T)",
		 r0.global.horizon / T, h / T);
	s.method = &gb_stepper_rk8pd;
	s.ode.rtol = 1e-12;
	s.ode.atol = 1e-14;
	s.estimate = GB_ESTIMATE_NONE;
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &ref, NULL) == GB_OK, "rk8pd reference");
	for (n = 1; n < r0.n_section && first == 0; n++)
		if (section_dist(&r0, &ref, n, n + 1) > GB_HORIZON_ERROR)
			first = n;
	printf("fig8-chaos: error to rk8pd rtol 1e-12 first above 0.1 at %zu T\n", first);
	GB_CHECK(first > 0 && fabs((double)first - h / T) <= 2,
		 "independent horizon %zu T within 2 T of %.6g T", first, h / T);
	gb_simulate_result_clear(&r);
	gb_simulate_result_clear(&r0);
	gb_simulate_result_clear(&ref);
}

/* Error mode at 1e-8 over `periods` against dop853 and rk8pd at rtol 1e-13. */
static void chaos_error_mode(double periods, int expect_met, double max_scatter,
			     double min_scatter)
{
	static const double x0[3] = { 1, 3, 0 };
	gb_simulate_spec s;
	gb_simulate_result e, a, b;
	double da, db, sc;

	chaos_init(&s, 2.6, x0, periods);
	s.method = &gb_stepper_dop853;
	s.ode.rtol = 1e-13;
	s.ode.atol = 1e-15;
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &a, NULL) == GB_OK, "dop853 reference");
	s.method = &gb_stepper_rk8pd;
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &b, NULL) == GB_OK, "rk8pd reference");
	s.target_error = 1e-8;
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &e, NULL) == GB_OK, "error mode");
	da = section_dist(&e, &a, 0, e.n_section);
	db = section_dist(&e, &b, 0, e.n_section);
	sc = section_dist(&a, &b, 0, a.n_section);
	printf("chaos %g T, error 1e-8: met %d (unmet %d) after %d runs, rtol %.2g, estimate "
	       "%.3g (companion %.3g, check %.3g); distance to dop853 1e-13 %.3g, rk8pd 1e-13 "
	       "%.3g; their scatter %.3g\n", periods, e.target_met, e.unmet, e.attempts,
	       e.ode.rtol, e.global.value, e.global.companion, e.global.check, da, db, sc);
	GB_CHECK(sc <= max_scatter && sc >= min_scatter, "the independent runs scatter by %.3g, "
		 "in [%.3g, %.3g]", sc, min_scatter, max_scatter);
	if (expect_met >= 0)
		GB_CHECK(e.target_met == expect_met, "target met %d, expected %d", e.target_met,
			 expect_met);
	if (e.target_met)
		GB_CHECK(e.global.checked && e.global.value <= 1e-8 && e.global.value >= da &&
			 e.global.value >= db, "a met target is checked (%d) and covers the "
			 "distances %.3g and %.3g (estimate %.3g)", e.global.checked, da, db,
			 e.global.value);
	else
		GB_CHECK(e.unmet != GB_UNMET_NONE, "an unmet target says why");
	gb_simulate_result_clear(&e);
	gb_simulate_result_clear(&a);
	gb_simulate_result_clear(&b);
}

/*
 * The error mode's pick is the rule stated in simulate.h: taylor up to
 * GB_SIMULATE_TAYLOR_MAX_ERROR = 1e-3 (the request's whole range below, to 1e-13),
 * dop853 above (to 0.1); and the run uses it (periodic gamma 2.7, 4 T).
 */
static void check_pick(void)
{
	static const struct { double e; const gb_stepper_type *m; } c[] = {
		{ 1e-13, &gb_stepper_taylor }, { 1e-6, &gb_stepper_taylor },
		{ 1e-3, &gb_stepper_taylor }, { 1.001e-3, &gb_stepper_dop853 },
		{ 1e-2, &gb_stepper_dop853 }, { 0.1, &gb_stepper_dop853 },
	};
	size_t i;

	for (i = 0; i < sizeof c / sizeof c[0]; i++)
		GB_CHECK(gb_simulate_pick(c[i].e) == c[i].m, "error %g picks %s", c[i].e,
			 c[i].m->name);
	for (i = 1; i < 5; i += 3) {
		gb_simulate_spec s;
		gb_simulate_result r;

		spec_init(&s, 4);
		s.target_error = c[i].e;
		GB_CHECK(gb_simulate_run(&s, NULL, NULL, &r, NULL) == GB_OK && r.method == c[i].m,
			 "the error-mode run at %g uses %s", c[i].e, c[i].m->name);
		GB_CHECK(r.target_met, "and meets its target %g", c[i].e);
		gb_simulate_result_clear(&r);
	}
}

static void check_start_tolerance(void)
{
	static const struct { double gamma, periods, e[3]; } c[2] = {
		{ 2.7, 20, { 1e-6, 1e-8, 1e-10 } }, { 2.6, 2, { 1e-6, 1e-7, 1e-8 } },
	};
	int i, k;

	for (i = 0; i < 2; i++) {
		gb_simulate_spec s;
		gb_simulate_result ref;

		spec_init(&s, c[i].periods);
		s.model.gamma = c[i].gamma;
		s.max_points = 2;
		s.method = &gb_stepper_dop853;
		s.ode.rtol = 1e-13;
		s.ode.atol = 1e-15;
		GB_CHECK(gb_simulate_run(&s, NULL, NULL, &ref, NULL) == GB_OK, "reference");
		for (k = 0; k < 3; k++) {
			gb_simulate_result r;
			double d;

			s.target_error = c[i].e[k];
			GB_CHECK(gb_simulate_run(&s, NULL, NULL, &r, NULL) == GB_OK, "error mode");
			d = section_dist(&r, &ref, 0, ref.n_section);
			printf("gamma %g, %g T, error %g: %d run(s), rtol %.2g, met %d, achieved %.3g "
			       "(%.2f of the request)\n", c[i].gamma, c[i].periods, c[i].e[k],
			       r.attempts, r.ode.rtol, r.target_met, d, d / c[i].e[k]);
			GB_CHECK(r.attempts == 1 && r.target_met && d <= c[i].e[k], "gamma %g error "
				 "%g: met on the first run (%d) within the request (%.3g)", c[i].gamma,
				 c[i].e[k], r.attempts, d);
			gb_simulate_result_clear(&r);
		}
		gb_simulate_result_clear(&ref);
	}
}

/* ---- checkpoints: a call resumed from a snapshot ends as the uninterrupted one ------ */

#define SNAPS_MAX 400

typedef struct snap_log {
	int n;                          /* snapshots copied */
	gb_sim_snap snap[SNAPS_MAX];
	int runs_at[SNAPS_MAX];         /* the integration under way at each */
} snap_log;

static double *dup_d(const double *src, size_t n)
{
	double *d = malloc((n > 0 ? n : 1) * sizeof *d);

	if (n > 0)
		memcpy(d, src, n * sizeof *d);
	return d;
}

static void log_save(const gb_sim_snap *sn, void *ctx)
{
	snap_log *l = ctx;
	gb_sim_run *runs;
	int i;

	if (l->n == SNAPS_MAX)
		return;
	runs = calloc((size_t)sn->nruns, sizeof *runs);
	for (i = 0; i < sn->nruns; i++) {
		gb_sim_run *r = &runs[i];
		const gb_simulate_result *a = &sn->runs[i].res;

		*r = sn->runs[i];
		r->res.t = dup_d(a->t, a->n);
		r->res.x = dup_d(a->x, 3 * a->n);
		r->res.section_t = dup_d(a->section_t, a->n_section);
		r->res.section_x = dup_d(a->section_x, 3 * a->n_section);
		r->res.spectrum_x = dup_d(a->spectrum_x, a->spectrum_n);
		r->probe = dup_d(sn->runs[i].probe, 3 * (size_t)sn->runs[i].nprobe);
	}
	l->snap[l->n].nruns = sn->nruns;
	l->snap[l->n].runs = runs;
	l->runs_at[l->n++] = sn->nruns - 1;
}

static void log_clear(snap_log *l)
{
	int k, i;

	for (k = 0; k < l->n; k++) {
		gb_sim_run *runs = (gb_sim_run *)l->snap[k].runs;

		for (i = 0; i < l->snap[k].nruns; i++) {
			free(runs[i].res.t);
			free(runs[i].res.x);
			free(runs[i].res.section_t);
			free(runs[i].res.section_x);
			free(runs[i].res.spectrum_x);
			free(runs[i].probe);
		}
		free(runs);
	}
	l->n = 0;
}

#define SAME_D(a, b) (memcmp(&(a), &(b), sizeof(double)) == 0)

/* Every bit of two results but the wall times; "" or what differs. */
static const char *same_sim(const gb_simulate_result *a, const gb_simulate_result *b)
{
	const gb_global_error *g = &a->global, *h = &b->global;

	if (a->n != b->n || memcmp(a->t, b->t, a->n * sizeof *a->t) != 0 ||
	    memcmp(a->x, b->x, 3 * a->n * sizeof *a->x) != 0)
		return "trajectory";
	if (a->n_section != b->n_section ||
	    memcmp(a->section_t, b->section_t, a->n_section * sizeof(double)) != 0 ||
	    memcmp(a->section_x, b->section_x, 3 * a->n_section * sizeof(double)) != 0)
		return "section";
	if (a->stats.nfe != b->stats.nfe || a->stats.accepted != b->stats.accepted ||
	    a->stats.rejected != b->stats.rejected || !SAME_D(a->stats.err_sum, b->stats.err_sum) ||
	    !SAME_D(a->stats.h_min, b->stats.h_min) || !SAME_D(a->stats.h_max, b->stats.h_max) ||
	    a->nfe_total != b->nfe_total || a->attempts != b->attempts ||
	    a->switches != b->switches || !SAME_D(a->ode.rtol, b->ode.rtol))
		return "counters";
	if (g->done != h->done || !SAME_D(g->value, h->value) || !SAME_D(g->prefix, h->prefix) ||
	    !SAME_D(g->companion, h->companion) || g->checked != h->checked ||
	    !SAME_D(g->check, h->check) || !SAME_D(g->horizon, h->horizon) ||
	    g->horizon_kind != h->horizon_kind || g->nfe != h->nfe ||
	    a->target_met != b->target_met || a->unmet != b->unmet)
		return "global error";
	if (!SAME_D(a->p.max_abs, b->p.max_abs) || !SAME_D(a->E.max_abs, b->E.max_abs))
		return "invariants";
	if (a->has_spectrum != b->has_spectrum || (a->has_spectrum &&
	    (a->spectrum.n_bins != b->spectrum.n_bins ||
	     memcmp(a->spectrum.psd, b->spectrum.psd, a->spectrum.n_bins * sizeof(double)) != 0)))
		return "spectrum";
	return "";
}

/*
 * Two calls, each run once uninterrupted with a save hook that copies every snapshot,
 * then resumed from snapshots early, in the middle and late (in different integrations):
 * the error-targeted mode (taylor, its companion and the dop853 check run over 16 T, a
 * spectrum, a transient of 2 T) and rk4 (h = 0.05, 12 T) with the prefix estimate. Each resumed call
 * gives every bit of the uninterrupted result (not the wall times); a snapshot of one
 * call offered to another (other tolerances) is refused (EINVAL at "resume").
 */
static void check_resume(void)
{
	static snap_log l;
	int c;

	for (c = 0; c < 2; c++) {
		gb_simulate_spec s;
		gb_simulate_result ref, r;
		gb_error err = {0};
		int pick[3], j;

		spec_init(&s, c == 0 ? 16 : 12);
		s.transient = 2 * gb_model_period(&s.model);
		if (c == 0) {
			s.target_error = 1e-7;
			s.spectrum.samples = 1024;
			s.spectrum.component = 1;
			s.spectrum.segments = 1;
			s.spectrum.max_bins = 64;
		} else {
			s.method = &gb_stepper_rk4;
			s.ode.h = 0.05;
			s.estimate = GB_ESTIMATE_PREFIX;
		}
		s.save = log_save;
		s.save_ctx = &l;
		GB_CHECK(gb_simulate_run(&s, NULL, NULL, &ref, &err) == GB_OK, "call %d: %s", c,
			 err.msg);
		s.save = NULL;
		GB_CHECK(l.n >= 6, "call %d: %d snapshots", c, l.n);
		if (l.n < 6)
			continue;
		printf("resume, call %d: %d snapshots over %d integrations\n", c, l.n,
		       l.runs_at[l.n - 1] + 1);
		pick[0] = 1;
		pick[1] = l.n / 2;
		pick[2] = l.n - 2;
		for (j = 0; j < 3; j++) {
			s.resume = &l.snap[pick[j]];
			memset(&err, 0, sizeof err);
			GB_CHECK(gb_simulate_run(&s, NULL, NULL, &r, &err) == GB_OK, "call %d resumed "
				 "at snapshot %d: %s", c, pick[j], err.msg);
			GB_CHECK(strcmp(same_sim(&ref, &r), "") == 0, "call %d resumed at snapshot %d "
				 "(integration %d): same result (%s differ)", c, pick[j],
				 l.runs_at[pick[j]], same_sim(&ref, &r));
			gb_simulate_result_clear(&r);
		}
		GB_CHECK(c == 1 || l.runs_at[l.n - 2] > 0, "the snapshots span integrations");
		/* another call's state: refused */
		s.resume = &l.snap[pick[1]];
		s.ode.h = 0.04;
		s.target_error = c == 0 ? 2e-7 : 0;
		memset(&err, 0, sizeof err);
		GB_CHECK(gb_simulate_run(&s, NULL, NULL, &r, &err) == GB_EINVAL &&
			 strcmp(err.field, "resume") == 0, "call %d: another call's snapshot "
			 "refused at resume (%s)", c, err.field);
		gb_simulate_result_clear(&r);
		gb_simulate_result_clear(&ref);
		log_clear(&l);
	}
}

int main(void)
{
	check_resume();
	check_start_tolerance();
	check_pick();
	check_invariants();
	check_rk4_agrees();
	check_structure();
	check_cancel();
	check_horizon_saturated();
	chaos_error_mode(15, 1, 1e-9, 0);
	chaos_error_mode(20, -1, 1e-8, 1e-9);
	chaos_error_mode(25, 0, 1e-4, 1e-7);
	return gb_test_done();
}
