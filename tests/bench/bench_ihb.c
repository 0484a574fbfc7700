/*
 * bench_ihb.c: `gimbal bench ihb [--quick]`: harmonic balance against shooting for the
 * rotating 1T orbit at gamma = 2.9 (from (-2, -3, -2)) and the 2T oscillation at 2.7
 * (from (1, 3, 0)): per N the distance to shooting on the section, the tail estimate,
 * incremental steps, time of the solve (LU share) and of Hill's method; shooting's time
 * for the same orbit at tol 1e-10 beside it. One run each (the times are single runs).
 * Then the branch timing: the whole 1T branches R+ and R- over gamma in [2.86, 3.08]
 * (R- to 3.10, where its doublings lie) by continuation (core/continuation.h, shooting,
 * dop853 at rtol 1e-12, tol 1e-10), with switching to 2T and 4T: the time, the points and
 * each bifurcation found beside the project's scan (tests/figures/REPORT.md).
 *
 * `gimbal bench ihb --gaps`: the cancel points instead. Whole ihb jobs (the api's
 * gb_job_run, as the daemon's worker runs them) with a progress function that notes the
 * longest time between two of its calls (from the start, and to the end), in the
 * thread's CPU time (what a loaded machine stretches into wall time) and wall time, and
 * the fractions around it: where a cancel waits longest (the goal: under 100 ms).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "api/api.h"
#include "core/continuation.h"
#include "core/ihb.h"
#include "core/shooting.h"
#include "tests/bench/bench.h"

static const gb_ode_opts gb_bi_opts = { .rtol = 1e-12, .atol = 1e-14 };

/* The shooting spec of the benches: q T from the section state after 300 periods from x0,
 * Newton to 1e-10 with dop853 at gb_bi_opts. */
static gb_status gb_bi_shooting_spec(const gb_model *m, const double x0[3], int q,
				     gb_shooting_spec *ss, gb_error *err)
{
	double end[6];
	gb_status rc = gb_shooting_orbit(m, &gb_stepper_dop853, &gb_bi_opts, x0, 300, 2, end,
					 NULL, NULL, err);

	memset(ss, 0, sizeof *ss);
	if (rc != GB_OK)
		return rc;
	ss->model = *m;
	ss->q = q;
	memcpy(ss->guess, end + 3, sizeof ss->guess);
	ss->tol = 1e-10;
	ss->max_iter = 50;
	ss->method = &gb_stepper_dop853;
	ss->ode = gb_bi_opts;
	return GB_OK;
}

static void gb_bi_case(const char *name, double gamma, const double x0[3], int q,
		       const int *Ns, int nN)
{
	gb_model m;
	gb_shooting_spec ss;
	gb_shooting_result sr;
	gb_error err = {0};
	int i, k;

	gb_model_init_paper(&m);
	m.gamma = gamma;
	if (gb_bi_shooting_spec(&m, x0, q, &ss, &err) != GB_OK)
		return;
	if (gb_shooting_run(&ss, NULL, NULL, &sr, &err) != GB_OK) {
		printf("%s: shooting failed: %s\n", name, err.msg);
		gb_shooting_result_clear(&sr);
		return;
	}
	printf("%s: shooting to 1e-10: %d iterations, %lu rhs evals, %.4f s, mu1 %.6g\n", name,
	       sr.iterations, sr.stats.nfe, sr.wall_s, sr.mult[0][0]);
	printf("  %5s %5s %10s %10s %5s %8s %8s %8s %10s\n", "N", "M", "|ihb-sh|", "tail",
	       "iter", "solve_s", "lu_s", "hill_s", "mu1");
	for (i = 0; i < nN; i++) {
		int N = Ns[i];
		double *g = malloc(2 * (size_t)(2 * N + 1) * sizeof *g), d = 0;
		long w = 0;
		gb_ihb_spec s;
		gb_ihb_result r;

		if (g == NULL)
			break;
		memset(&s, 0, sizeof s);
		if (gb_ihb_guess_trajectory(&m, x0, 300, q, N, &gb_stepper_dop853, &gb_bi_opts, g,
					    &w, NULL, NULL, NULL, &err) == GB_OK) {
			s.model = m;
			s.q = q;
			s.N = N;
			s.winding = w;
			s.guess = g;
			s.guess_N = N;
			s.tol = 1e-10;
			s.max_iter = 60;
			s.method = &gb_stepper_dop853;
			s.ode = gb_bi_opts;
			if (gb_ihb_run(&s, NULL, NULL, &r, &err) == GB_OK) {
				for (k = 0; k < 3 * q; k++)
					d = fmax(d, fabs(k % 3 == 1 ? remainder(r.section[k] -
										sr.section[k], 2 * M_PI)
								    : r.section[k] - sr.section[k]));
				printf("  %5d %5d %10.2e %10.2e %5d %8.3f %8.3f %8.3f %10.6g\n", N,
				       r.M, d, r.tail, r.iterations,
				       r.wall_s - r.wall_hill_s, r.wall_solve_s, r.wall_hill_s,
				       r.mult[0][0]);
			} else {
				printf("  %5d: %s\n", N, err.msg);
			}
			gb_ihb_result_clear(&r);
		}
		free(g);
	}
	gb_shooting_result_clear(&sr);
}

static double gb_bi_now(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/*
 * The automatic N (gb_ihb_run_auto, as the ihb job without harmonics): the former way
 * (growth by 3/2 from 64 q, GSL's LU and eigenvalue code, whose CBLAS calls now resolve
 * to OpenBLAS, so the former wall of the reference CBLAS is not reproduced here) and
 * the current one (N from the decay of the harmonics, LAPACK on OpenBLAS), in the same
 * run, from the same guess (the job's: 300 periods, then shooting when asked, sampled at
 * N = 1024); both times include the final solve with the halving estimate, the monodromy
 * and Hill's multipliers on 96 harmonics, not the guess (its time beside).
 */
static void gb_bi_auto(const char *name, double gamma, const double x0[3], int q, int shoot,
		       double tt, int legacy)
{
	gb_model m;
	gb_error err = {0};
	double *g = malloc(2 * (2 * 1024 + 1) * sizeof *g), y0[3], t0 = gb_bi_now(), tg;
	long w = 0, tp = 300;
	int k;

	if (g == NULL)
		return;
	gb_model_init_paper(&m);
	m.gamma = gamma;
	memcpy(y0, x0, sizeof y0);
	if (shoot) {
		gb_shooting_spec ss;
		gb_shooting_result sr;
		int per, tries;

		if (gb_bi_shooting_spec(&m, x0, q, &ss, &err) != GB_OK)
			goto out;
		if (gb_shooting_run_minimal(&ss, NULL, NULL, &sr, &per, &tries, &err) == GB_OK) {
			memcpy(y0, sr.section, sizeof y0);
			tp = 0;
		}
		gb_shooting_result_clear(&sr);
	}
	if (gb_ihb_guess_trajectory(&m, y0, tp, q, 1024, &gb_stepper_dop853, &gb_bi_opts, g, &w,
				    NULL, NULL, NULL, &err) != GB_OK)
		goto out;
	tg = gb_bi_now() - t0;
	printf("%s, truncation_tol %.0e (guess %.2f s):\n", name, tt, tg);
	for (k = legacy ? 0 : 1; k < 2; k++) {
		gb_ihb_auto_spec a;
		gb_ihb_result r;
		int trials = 0;
		double t1 = gb_bi_now();
		gb_status rc;

		memset(&a, 0, sizeof a);
		a.base.model = m;
		a.base.q = q;
		a.base.winding = w;
		a.base.guess = g;
		a.base.guess_N = 1024;
		a.base.tol = 1e-10;
		a.base.max_iter = 60;
		a.base.method = &gb_stepper_dop853;
		a.base.ode = gb_bi_opts;
		a.base.reference_solver = k == 0;
		a.truncation_tol = tt;
		a.N0 = 64 * q > 256 ? 256 : 64 * q;
		a.N_max = 1024;
		a.legacy = k == 0;
		rc = gb_ihb_run_auto(&a, NULL, NULL, &r, &trials, &err);
		printf("  %-32s %7.2f s  N %4d  trials %d  tail %.2e  mu1 %+.6g  %s\n",
		       k == 0 ? "former (x 3/2, GSL's LU code)" : "now (predicted N, LAPACK)",
		       gb_bi_now() - t1, r.N, trials, r.tail, r.mult[0][0],
		       rc == GB_OK ? (r.period == q ? "" : "SHORTER ORBIT") : err.msg);
		gb_ihb_result_clear(&r);
	}
out:
	free(g);
}

static void gb_bi_branch(const char *name, const double x0[3], long w, double to,
			 const char *scan)
{
	gb_cont_spec s;
	gb_cont_result r;
	gb_error err = {0};
	double end[6];
	int k, pts = 0;

	memset(&s, 0, sizeof s);
	gb_model_init_paper(&s.model);
	s.model.gamma = 2.95;
	s.method = &gb_stepper_dop853;
	s.ode = gb_bi_opts;
	if (gb_shooting_orbit(&s.model, s.method, &s.ode, x0, 300, 2, end, NULL, NULL, &err) !=
	    GB_OK)
		return;
	memcpy(s.x0, end + 3, sizeof s.x0);
	s.parameter = 8;                 /* gamma */
	s.from = 2.86;
	s.to = to;
	s.q = 1;
	s.winding = w;
	s.max_points = 400;
	s.max_q = 4;
	s.tol = 1e-10;
	if (gb_cont_run(&s, NULL, NULL, &r, &err) != GB_OK) {
		printf("%s: continuation failed: %s\n", name, err.msg);
		gb_cont_result_clear(&r);
		return;
	}
	for (k = 0; k < r.nbranch; k++)
		pts += r.br[k].n;
	printf("%s over gamma [2.86, %.2f]: %.2f s, %d branches, %d points, %lu flows\n", name,
	       to, r.wall_s, r.nbranch, pts, r.maps);
	for (k = 0; k < r.nbif; k++)
		printf("  %-15s %dT at gamma %.6f, mu %+.12f%+.1ei\n",
		       gb_cont_bif_name(r.bif[k].type), r.br[r.bif[k].branch].q, r.bif[k].at.p,
		       r.bif[k].mult[0], r.bif[k].mult[1]);
	printf("  scan (step 0.001): %s\n", scan);
	gb_cont_result_clear(&r);
}

typedef struct gb_bi_gap {
	double c, w;          /* thread CPU and wall time of the last call */
	double gc, gw;        /* the longest gap (CPU) and its wall time */
	double f0, f1, f;     /* the fractions before and after it; the last one */
	long calls;
} gb_bi_gap;

static double gb_bi_cpu(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double gb_bi_now(void);

static void gb_bi_gap_note(gb_bi_gap *g, double f)
{
	double c = gb_bi_cpu(), w = gb_bi_now();

	if (c - g->c > g->gc) {
		g->gc = c - g->c;
		g->gw = w - g->w;
		g->f0 = g->f;
		g->f1 = f;
	}
	g->c = c;
	g->w = w;
	g->f = f;
	g->calls++;
}

static int gb_bi_gap_fn(double f, void *ctx)
{
	gb_bi_gap_note(ctx, f);
	return 0;
}

static void gb_bi_gaps(const char *name, const char *spec)
{
	gb_problem p;
	gb_job *job = gb_job_parse(spec, strlen(spec), &p);
	gb_bi_gap g = { 0 };
	char *result = NULL;
	size_t len = 0;
	gb_status rc;
	double c0;

	if (job == NULL) {
		printf("%s: %s\n", name, p.detail);
		return;
	}
	g.c = c0 = gb_bi_cpu();
	g.w = gb_bi_now();
	rc = gb_job_run(job, gb_bi_gap_fn, &g, &result, &len, &p);
	gb_bi_gap_note(&g, 1);      /* to the end */
	printf("  %-44s %s, %7.2f s CPU, %6ld checks, longest gap %6.1f ms CPU (%6.1f ms "
	       "wall) between progress %.4f and %.4f\n", name, rc == GB_OK ? "done" : "failed",
	       g.c - c0, g.calls - 1, 1e3 * g.gc, 1e3 * g.gw, g.f0, g.f1);
	free(result);
	gb_job_free(job);
}

int gb_bench_ihb(int argc, char **argv)
{
	double a[3] = { 1, 3, 0 }, b[3] = { -2, -3, -2 }, c[3] = { -2, -3, -3 },
	       d[3] = { 0, 0, 0.6 };
	int N1[] = { 64, 128, 192, 256, 384, 512 }, N2[] = { 128, 256, 384, 512, 768 };
	int quick = argc > 0 && strcmp(argv[0], "--quick") == 0;

	if (argc > 0 && strcmp(argv[0], "--gaps") == 0) {
		printf("gimbal bench ihb --gaps: the longest time between two cancel checks\n");
		gb_bi_gaps("N 256, Hill at 256 harmonics",
			   "{\"kind\":\"ihb\",\"harmonics\":256,\"hill_harmonics\":256}");
		gb_bi_gaps("2T gamma 2.7, N 256, Hill at 192 (unresolved)",
			   "{\"kind\":\"ihb\",\"model\":{\"gamma\":2.7},\"q\":2,"
			   "\"harmonics\":256,\"hill_harmonics\":192,\"initial\":[1,3,0]}");
		gb_bi_gaps("continuation on ihb, N 128",
			   "{\"kind\":\"ihb\",\"harmonics\":128,\"model\":{\"gamma\":2.9},"
			   "\"initial\":[-2,-3,-2],\"continuation\":{\"from\":2.86,\"to\":3.08,"
			   "\"on\":\"ihb\"}}");
		return 0;
	}

	printf("gimbal bench ihb: dense LU and Hill by LAPACK (OpenBLAS), M = 4 N rounded up to "
	       "a power of two\n");
	gb_bi_case("1T gamma 2.9 winding +1", 2.9, b, 1, N1, quick ? 3 : 6);
	gb_bi_case("2T gamma 2.7 winding 0", 2.7, a, 2, N2, quick ? 2 : 5);
	printf("\nautomatic N: the former way and the current one (targets: a 1T to 1e-6 in "
	       "<= 1 s, a 2T in <= 3 s)\n");
	gb_bi_auto("1T gamma 3.03 R- from (-2, -3, -2)", 3.03, b, 1, 0, 1e-6, 1);
	gb_bi_auto("1T gamma 3.03 R- from (-2, -3, -2)", 3.03, b, 1, 0, 1e-7, !quick);
	gb_bi_auto("unstable 1T gamma 2.7 (shooting guess)", 2.7, a, 1, 1, 1e-6, !quick);
	gb_bi_auto("unstable 1T gamma 2.7 (shooting guess)", 2.7, a, 1, 1, 1e-7, !quick);
	gb_bi_auto("2T gamma 2.7 from (1, 3, 0)", 2.7, a, 2, 0, 1e-6, !quick);
	gb_bi_auto("2T gamma 3.059 R+ from (0, 0, 0.6) (shooting guess)", 3.059, d, 2, 1, 1e-6,
		   !quick);
	printf("\nbranches by continuation (shooting, pseudo-arclength; target: under 60 s)\n");
	gb_bi_branch("R+ (winding +1)", c, 1, 3.08, "1T on [2.865, 3.053], 2T from 3.054, 4T from "
		     "3.064, 8T at 3.066");
	gb_bi_branch("R- (winding -1)", a, -1, 3.10, "1T on [2.896, 3.083], 2T from 3.084, 4T from "
		     "3.095, 8T from 3.0976");
	return 0;
}
