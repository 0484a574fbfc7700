/*
 * bifurcation.c: the bifurcation job. For each value of a model parameter, the section
 * points tau = n T after a transient, their period (the smallest of 1, 2, 3, ..., 64 that
 * repeats, or 0 with the reason), their winding (the mean, and at a period p the whole
 * turns of beta over the p periods as the fraction turns / p) and optionally the largest
 * Lyapunov exponent.
 *
 * Its fields: gb_bifurcation_rows below (`gimbal fields bifurcation`).
 *
 * Tasks: in fixed mode every value is a task (the server spreads them over its workers);
 * in follow mode the values form one task, each starting from the last section state of
 * the previous (one attractor's branch).
 *
 * Early end of the transient (transient_exit "early", the default; follow mode without a
 * torque): gb_section_run with settle_tol = min(period_tol, rtol) / 10 (core/section.h:
 * a window rule proposes a settled period-p cycle; a linear test decides, from the
 * one-period Jacobians of the run's own section points: the p-map's multipliers below
 * 0.9 in modulus (else the whole transient: near a bifurcation), and the distance to the
 * p-map's fixed point, carried over the sample, within settle_tol; then it samples at
 * the cycle's phase of the full transient, checked on the sample, else the value is run
 * again with the whole transient). A branch starts each value on the previous one's
 * attractor, so a periodic value settles in some 13-60 periods instead of 300; chaotic
 * values run the whole transient. Below the integration's noise floor the bound cannot
 * be met. Measured on the paper-size diagram (both branches, taylor rtol 1e-6, 601
 * values) against transient_exit "full": at each of the 732 values that ended early the
 * whole transient from the same start gives the same period and points within 9.6e-8
 * (settle_tol 1e-7); the branches' 19 period differences are all at values whose start
 * differs (a chaotic value before them amplifies any difference of its start): see the
 * README. tests/api/test_analyses.c compares a reduced branch against "full".
 *
 * Batched fixed mode: with dop853 and no hmax (the batch has none), with or without a
 * torque (each lane its own, of the model's kind: a torque sweep's values), a task is a group of GB_BIF_GROUP
 * consecutive values integrated in lockstep by gb_batch_section_run (core/batch.h:
 * SIMD across trajectories, per-lane step control, the path picked at run time), then
 * classified per value by gb_section_result_finish, the step gb_section_run ends with.
 * The group is fixed by the spec, not by the workers, so the result is the same for
 * any number of them. Lanes take gb_section_run's steps up to rounding (the vector
 * sines differ by an ulp), so a diagram agrees with the scalar one to the tolerance's
 * global error, not bitwise (tests/api/test_analyses.c compares them). A lane's numbers
 * do not depend on its group-mates (core/batch.h), so the group size changes the cost,
 * not the result. GB_BIF_GROUP = 8: one AVX-512 vector, two AVX2 ones. Measured on the
 * paper-size diagram (601 values, 300 + 64 periods, rtol 1e-7, `gimbal run --workers 2`,
 * user CPU of three interleaved runs on a shared machine): groups of 4 8.19-8.94 s (an
 * AVX-512 vector half padding), 8 5.57-6.39 s, 16 5.41-6.02 s; 8 and 16 are within the
 * noise, and 8 gives the workers twice as many tasks to share.
 */
#include "api/desc.h"

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/batch.h"
#include "core/batch_tangent.h"
#include "core/lyapunov.h"
#include "core/section.h"

#define GB_BIF_WORK_MAX 5e6     /* values x (transient + sample) periods of one job */
#define GB_BIF_GROUP 8          /* values of a batched task */

typedef struct gb_bif_job {
	gb_model model;            /* the base parameters */
	gb_torque torque;          /* model.torque (GB_TORQUE_NONE: none) */
	gb_sweep sweep;            /* the swept parameter and its values */
	double initial[3];         /* start of the first (follow) or of every (fixed) value */
	long transient_periods;    /* dropped periods per value */
	long sample_periods;       /* section points kept per value */
	int wrap;                  /* beta into (-pi, pi] in the result */
	int lyapunov;              /* also the largest exponent per value */
	double period_tol;         /* period detection tolerance */
	int transient_exit;        /* 0 early (the default; follow mode, no torque), 1 full */
	gb_integrator integ;       /* method and tolerances */
} gb_bif_job;

static const char *const gb_bif_exits[] = { "early", "full", NULL };

static double gb_bif_horizon(const gb_fctx *c)
{
	const gb_bif_job *j = c->spec;

	return (double)(j->transient_periods + j->sample_periods) * c->T;
}

static const gb_integrator_rules gb_bif_rules = {
	.allow_error = 0, .default_error = 0, .default_method = &gb_stepper_dop853,
	.default_rtol = 1e-8, .estimate = 0, .horizon = gb_bif_horizon,
	.horizon_ptr = "/transient_periods",
};

/* The work of one job: values x (transient + sample) periods. */
static int gb_bif_check_work(gb_fctx *c, const gb_fdesc *f, const char *ptr, gb_problem *p)
{
	const gb_bif_job *j = c->spec;

	if ((double)j->sweep.count * (double)(j->transient_periods + j->sample_periods) >
	    GB_BIF_WORK_MAX)
		return gb_problem_set(p, 422, "out-of-range", NULL, "/transient_periods",
				      "%zu values x %ld periods is more than the %g periods one "
				      "job may integrate", j->sweep.count,
				      j->transient_periods + j->sample_periods, GB_BIF_WORK_MAX);
	return gb_torque_check_work(&j->torque, (double)(j->transient_periods +
				    j->sample_periods) * c->T, (double)j->sweep.count,
				    "the sweep's runs", p);
}

static const double gb_bif_initial[3] = { 1.0, 3.0, 0.0 };

#define BIF(m) offsetof(gb_bif_job, m)

static const gb_model_arg gb_bif_model_arg = { BIF(torque) };

const gb_fdesc gb_bifurcation_rows[] = {
	{ .name = "kind", .type = GB_F_KIND },
	{ .name = "model", .type = GB_F_CUSTOM, .off = BIF(model), .custom = &gb_fc_model,
	  .arg = &gb_bif_model_arg,
	  .doc = "The base parameters; the swept one takes each value in turn." },
	GB_SWEEP_ROWS(gb_bif_job, sweep, 0, 2.5, 3.1, 61),
	{ .name = "initial", .type = GB_F_STATE, .off = BIF(initial),
	  .dflt_state = gb_bif_initial, .doc = "Start of the first value (follow) or of "
	  "every value (fixed).", .form = "{\"group\":\"Sweep\"}" },
	{ .name = "transient_periods", .type = GB_F_INTEGER, .off = BIF(transient_periods),
	  .flags = GB_FD_MIN | GB_FD_MAX, .lo = 0, .hi = 100000, .dflt = 300,
	  .doc = "Forcing periods dropped at each value before the section points are kept.",
	  .form = "{\"group\":\"Sweep\"}" },
	{ .name = "sample_periods", .type = GB_F_INTEGER, .off = BIF(sample_periods),
	  .flags = GB_FD_MIN | GB_FD_MAX, .lo = 1, .hi = 4096, .dflt = 64,
	  .check = gb_bif_check_work, .doc = "Section points kept per value (values x "
	  "(transient_periods + sample_periods) at most 5e6).",
	  .form = "{\"group\":\"Sweep\"}" },
	{ .name = "wrap", .type = GB_F_BOOL, .off = BIF(wrap), .dflt = 1,
	  .doc = "beta into (-pi, pi] in the result.",
	  .form = "{\"group\":\"Sweep\",\"label\":\"wrap beta\"}" },
	{ .name = "period_tol", .type = GB_F_NUMBER, .off = BIF(period_tol),
	  .flags = GB_FD_MIN | GB_FD_MIN_OPEN | GB_FD_MAX, .lo = 0, .hi = 1,
	  .dflt = GB_SECTION_TOL_DEFAULT, .doc = "Two section points closer than this are "
	  "the same point (period detection).", .form = "{\"group\":\"Sweep\"}" },
	{ .name = "transient_exit", .type = GB_F_ENUM, .off = BIF(transient_exit),
	  .names = gb_bif_exits, .dflt = 0, .flags = GB_FD_OMIT_DEFAULT,
	  .doc = "early (the default; follow mode without a torque): a value's transient ends "
	  "once its section points have settled on a periodic cycle, decided by a linear "
	  "test of that cycle: the multipliers of its p-period map from the run's own "
	  "section points (any |mu| >= 0.9: near a bifurcation, the whole transient runs) "
	  "and the distance to its fixed point, (M - I)^-1 of the last cycle's step, carried "
	  "over the sample, at most min(period_tol, rtol) / 10; at the cycle's phase of the "
	  "whole transient; checked on the sample, else the whole transient is run. Points "
	  "then equal the whole transient's from the same start within that bound. full: "
	  "every transient period. Fixed mode and torques always run every period.",
	  .form = "{\"group\":\"Sweep\",\"more\":true}" },
	{ .name = "lyapunov", .type = GB_F_BOOL, .off = BIF(lyapunov), .dflt = 0,
	  .doc = "Also the largest Lyapunov exponent at each value (over sample_periods).",
	  .form = "{\"group\":\"Sweep\",\"label\":\"largest exponent\"}" },
	{ .name = "integrator", .type = GB_F_CUSTOM, .off = BIF(integ),
	  .custom = &gb_fc_integrator, .arg = &gb_bif_rules, .doc = "A method and its "
	  "tolerances (no error-targeted mode, no estimate field). Default dop853, rtol "
	  "1e-8, atol rtol / 100.", .form = "{\"label\":\"Integrator\"}" },
	{ .name = NULL }
};

static int gb_bif_parse(const json_t *root, void *spec, gb_problem *p)
{
	gb_fctx c = { .root = root, .spec = spec };

	return gb_desc_parse(gb_bifurcation_rows, root, "", &c, p);
}

static void gb_bif_clear(void *spec)
{
	gb_sweep_clear(&((gb_bif_job *)spec)->sweep);
}

/* Fixed mode the batched stepper can run: dop853 with rtol/atol only (no hmax). */
static int gb_bif_batched(const gb_bif_job *j)
{
	return !j->sweep.follow && j->integ.method == &gb_stepper_dop853 &&
	       j->integ.ode.hmax == 0 && j->integ.ode.h == 0 && j->integ.ode.max_steps == 0;
}

static size_t gb_bif_ntasks(const void *spec)
{
	const gb_bif_job *j = spec;

	if (gb_bif_batched(j))
		return (j->sweep.count + GB_BIF_GROUP - 1) / GB_BIF_GROUP;
	return j->sweep.follow ? 1 : j->sweep.count;
}

/* What one parameter value gave. */
typedef struct gb_bif_point {
	double *x;              /* 3 n section states (beta as integrated) */
	long n;                 /* their number */
	int period;             /* 1, 2, .., 64 or 0 */
	gb_section_reason reason; /* why period is what it is */
	long turns;             /* turns of beta over period forcing periods (0 at 0) */
	double residual;        /* periodicity residual */
	double winding;         /* turns of beta per period */
	double lmax, lerr;      /* largest exponent and its error (when asked) */
	long transient;         /* transient periods integrated (fewer when it ended early) */
	int redone;             /* 1: ended early, failed the check, run again in full */
	unsigned long nfe;      /* RHS evaluations */
	unsigned long steps;    /* steps */
	double err_sum;         /* local error estimates */
	double wall_s;          /* wall time */
} gb_bif_point;

/* A task's output: points [first, first + count). */
typedef struct gb_bif_out {
	size_t first, count;
	gb_bif_point *pts;
	gb_batch_isa isa;       /* batched: the path that ran (else 0) */
	int width;              /* batched: lanes a vector (else 0) */
} gb_bif_out;

static void gb_bif_out_free(void *out)
{
	gb_bif_out *o = out;
	size_t i;

	if (o == NULL)
		return;
	for (i = 0; o->pts != NULL && i < o->count; i++)
		free(o->pts[i].x);
	free(o->pts);
	free(o);
}

/* Progress of value k of n inside one task. */
typedef struct gb_bif_prog {
	gb_progress_fn fn;
	void *ctx;
	size_t k, n;
	double share;          /* of the value's work done by the section run */
	double lo;             /* start within the value */
} gb_bif_prog;

static int gb_bif_progress(double f, void *ctx)
{
	gb_bif_prog *b = ctx;

	return b->fn(((double)b->k + b->lo + b->share * f) / (double)b->n, b->ctx);
}

/*
 * The largest exponent at model m (torque q) over sample_periods from pt's first sample,
 * into pt. Without a torque the run starts from the first sample at tau = 0 (a section
 * time: the forcing's phase is 0 there). A torque is not periodic in T in general (its
 * own omega, its t_on, a square wave's switches), so with one the run starts where the
 * value's section run started (x0 at tau = 0) and repeats its transient on the same
 * steps, reaching the first sample at its own time: the exponent is of the trajectory
 * the section points are of, at the cost of the transient once more. In follow mode
 * either start has its beta reduced modulo 2 pi, as gb_section_run integrates it (a
 * branch's beta grows by 2 pi a period on a rotating orbit, and its rounding with it);
 * fixed mode starts from the spec's initial, as gb_batch_section_run does.
 */
static void gb_bif_lyapunov_spec(const gb_bif_job *j, const gb_model *m, const gb_torque *q,
				 const double x0[3], const gb_bif_point *pt,
				 gb_lyapunov_spec *ls)
{
	memset(ls, 0, sizeof *ls);
	ls->model = *m;
	ls->torque = *q;
	if (q->kind == GB_TORQUE_NONE) {
		memcpy(ls->initial, pt->x, sizeof ls->initial);   /* a section time: phase 0 */
		ls->transient_periods = 0;
	} else {
		memcpy(ls->initial, x0, sizeof ls->initial);
		ls->transient_periods = j->transient_periods;
	}
	ls->periods = j->sample_periods;
	ls->method = j->integ.method;
	ls->ode = j->integ.ode;
}

/* The exponent of lr into pt, its cost added to the value's. */
static void gb_bif_lyapunov_take(const gb_lyapunov_result *lr, gb_bif_point *pt)
{
	pt->lmax = lr->exponents[0];
	pt->lerr = lr->error[0];
	pt->nfe += lr->stats.nfe;
	pt->steps += lr->stats.accepted + lr->stats.rejected;
	pt->wall_s += lr->wall_s;
}

static gb_status gb_bif_lyapunov(const gb_bif_job *j, const gb_model *m, const gb_torque *q,
				 const double x0[3], gb_progress_fn fn, void *ctx,
				 gb_bif_point *pt, gb_problem *p)
{
	gb_lyapunov_spec ls;
	gb_lyapunov_result lr;
	gb_error err = {0};
	gb_status rc;

	gb_bif_lyapunov_spec(j, m, q, x0, pt, &ls);
	if (j->sweep.follow)        /* as gb_section_run integrates it */
		ls.initial[1] = remainder(ls.initial[1], 2 * M_PI);
	rc = gb_lyapunov_run(&ls, fn, ctx, &lr, &err);
	if (rc != GB_OK)
		return gb_core_failed(rc, &err, p);
	gb_bif_lyapunov_take(&lr, pt);
	return GB_OK;
}

/* settle_tol of the section runs: min(period_tol, rtol) / 10 when early, else 0. */
static double gb_bif_settle_tol(const gb_bif_job *j)
{
	double r = j->integ.ode.rtol > 0 ? j->integ.ode.rtol : j->period_tol;

	if (!j->sweep.follow || j->transient_exit != 0 || j->torque.kind != GB_TORQUE_NONE)
		return 0;
	return fmin(j->period_tol, r) / 10;
}

/* One value: section run from x0, then the exponent from the first sample. */
static gb_status gb_bif_value(const gb_bif_job *j, double v, const double x0[3],
			      gb_bif_prog *bp, gb_bif_point *pt, gb_problem *p)
{
	gb_section_spec s;
	gb_section_result r;
	gb_error err = {0};
	gb_status rc;

	memset(&s, 0, sizeof s);
	s.model = j->model;
	s.torque = j->torque;
	gb_sweep_apply(j->sweep.parameter, v, &s.model, &s.torque);
	memcpy(s.initial, x0, sizeof s.initial);
	s.transient_periods = j->transient_periods;
	s.sample_periods = j->sample_periods;
	s.method = j->integ.method;
	s.ode = j->integ.ode;
	s.period_tol = j->period_tol;
	s.settle_tol = gb_bif_settle_tol(j);
	bp->share = j->lyapunov ? 0.5 : 1.0;
	bp->lo = 0;
	rc = gb_section_run(&s, bp->fn ? gb_bif_progress : NULL, bp, &r, &err);
	if (rc != GB_OK)
		return gb_core_failed(rc, &err, p);
	pt->x = r.x;
	pt->n = r.n;
	pt->period = r.period;
	pt->reason = r.cls.reason;
	pt->turns = r.cls.turns;
	pt->residual = r.residual;
	pt->winding = r.winding;
	pt->nfe = r.stats.nfe;
	pt->steps = r.stats.accepted + r.stats.rejected;
	pt->err_sum = r.stats.err_sum;
	pt->wall_s = r.wall_s;
	pt->transient = r.transient_used;
	pt->redone = r.settle_redone;
	r.x = NULL;                 /* now owned by pt */
	if (j->lyapunov) {
		bp->lo = 0.5;
		return gb_bif_lyapunov(j, &s.model, &s.torque, x0, bp->fn ? gb_bif_progress : NULL,
				       bp, pt, p);
	}
	return GB_OK;
}

/* Progress of a batched task: a + b f of the task. */
typedef struct gb_bif_gprog {
	gb_progress_fn fn;
	void *ctx;
	double a, b;
} gb_bif_gprog;

static int gb_bif_gprogress(double f, void *ctx)
{
	gb_bif_gprog *g = ctx;

	return g->fn(g->a + g->b * f, g->ctx);
}

static double gb_bif_now(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/*
 * The exponents of a batched task's values (o's points classified, their first samples
 * in pt->x): one gb_batch_lyapunov_run over the group's lanes (each lane's numbers its
 * own: batch_tangent.h), from each value's spec as gb_bif_lyapunov builds it, so the
 * lanes take the scalar run's steps up to rounding. Progress: the second part of the
 * task (gp from share to 1).
 */
static gb_status gb_bif_group_lyapunov(const gb_bif_job *j, gb_bif_out *o, const gb_model *m,
				       const gb_torque *q, const double (*x0)[3], double share,
				       gb_bif_gprog *gp, gb_problem *p)
{
	gb_lyapunov_spec ls[GB_BIF_GROUP];
	gb_lyapunov_result lr[GB_BIF_GROUP];
	gb_progress_fn fn = gp->fn != NULL ? gb_bif_gprogress : NULL;
	gb_error err = {0};
	gb_status rc = GB_OK;
	size_t k;

	for (k = 0; k < o->count; k++)
		gb_bif_lyapunov_spec(j, &m[k], &q[k], x0[k], &o->pts[k], &ls[k]);
	if (!gb_batch_lyapunov_supported(&ls[0])) {
		gp->b = (1 - share) / (double)o->count;
		for (k = 0; k < o->count && rc == GB_OK; k++) {
			gp->a = share + gp->b * (double)k;
			rc = gb_bif_lyapunov(j, &m[k], &q[k], x0[k], fn, gp, &o->pts[k], p);
		}
		return rc;
	}
	gp->a = share;
	gp->b = 1 - share;
	rc = gb_batch_lyapunov_run(ls, o->count, GB_BATCH_AUTO, fn, gp, lr, &err);
	if (rc != GB_OK)
		return gb_core_failed(rc, &err, p);
	for (k = 0; k < o->count; k++)
		gb_bif_lyapunov_take(&lr[k], &o->pts[k]);
	return GB_OK;
}

/*
 * A batched task: the values of o (at most GB_BIF_GROUP), every one from j->initial, in
 * one gb_batch_section_run; each value classified as gb_section_run does and, with
 * lyapunov, the exponents of the group in one batched tangent run from the first
 * samples (gb_bif_group_lyapunov). Cost per value: its lane's counters (gb_batch_lane:
 * what the lane computed, idling not counted) and an equal share of the batch's wall
 * time. Progress: the sections are the first half of the task with lyapunov (all of it
 * without), the exponents the second.
 */
static gb_status gb_bif_group(const gb_bif_job *j, gb_bif_out *o, gb_progress_fn progress,
			      void *ctx, gb_problem *p)
{
	gb_model m[GB_BIF_GROUP];
	gb_torque q[GB_BIF_GROUP];
	double x0[GB_BIF_GROUP][3], *out, wall, share = j->lyapunov ? 0.5 : 1.0;
	gb_batch_lane ln[GB_BIF_GROUP];
	gb_bif_gprog gp = { progress, ctx, 0, share };
	gb_batch_opts bo;
	gb_batch_stats st;
	gb_error err = {0};
	size_t k, ns = (size_t)j->sample_periods;
	gb_status rc;

	for (k = 0; k < o->count; k++) {
		m[k] = j->model;
		q[k] = j->torque;
		gb_sweep_apply(j->sweep.parameter, j->sweep.values[o->first + k], &m[k], &q[k]);
		memcpy(x0[k], j->initial, sizeof x0[k]);
	}
	out = malloc(o->count * ns * 3 * sizeof *out);
	if (out == NULL)
		goto nomem;
	memset(&bo, 0, sizeof bo);
	bo.rtol = j->integ.ode.rtol;
	bo.atol = j->integ.ode.atol;
	bo.isa = GB_BATCH_AUTO;
	bo.progress = progress != NULL ? gb_bif_gprogress : NULL;
	bo.progress_ctx = &gp;
	bo.lanes = ln;
	bo.torques = j->torque.kind != GB_TORQUE_NONE ? q : NULL;
	wall = gb_bif_now();
	rc = gb_batch_section_run(m, (const double (*)[3])x0, o->count, j->transient_periods,
				  j->sample_periods, &bo, out, &st, &err);
	wall = gb_bif_now() - wall;
	if (rc != GB_OK) {
		rc = gb_core_failed(rc, &err, p);
		goto done;
	}
	o->isa = st.isa;
	o->width = st.width;
	for (k = 0; k < o->count && rc == GB_OK; k++) {
		gb_bif_point *pt = &o->pts[k];
		gb_section_result r;

		memset(&r, 0, sizeof r);
		r.x = malloc(ns * 3 * sizeof *r.x);
		if (r.x == NULL)
			goto nomem;
		memcpy(r.x, out + k * ns * 3, ns * 3 * sizeof *r.x);
		r.n = j->sample_periods;
		gb_section_result_finish(&r, j->period_tol);
		pt->x = r.x;            /* now owned by pt */
		pt->n = r.n;
		pt->period = r.period;
		pt->reason = r.cls.reason;
		pt->turns = r.cls.turns;
		pt->residual = r.residual;
		pt->winding = r.winding;
		pt->nfe = ln[k].nfe;
		pt->steps = ln[k].accepted + ln[k].rejected;
		pt->err_sum = ln[k].err_sum;
		pt->wall_s = wall / (double)o->count;
		pt->transient = j->transient_periods;
	}
	if (j->lyapunov)
		rc = gb_bif_group_lyapunov(j, o, m, q, (const double (*)[3])x0, share, &gp, p);
done:
	free(out);
	return rc;
nomem:
	gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
	rc = GB_ENOMEM;
	goto done;
}

static double gb_bif_beta(const gb_bif_job *j, double b);

/* Value k of o as a partial result (gb_report_item): its index, value, period, winding,
 * section points (beta as in the result) and largest exponent when asked. */
static void gb_bif_report(const gb_bif_job *j, const gb_bif_out *o, size_t k,
			  gb_progress_fn progress, void *ctx)
{
	const gb_bif_point *pt = &o->pts[k];
	json_t *item = json_object(), *pts = json_array();
	size_t v = o->first + k;
	long q;

	for (q = 0; item != NULL && pts != NULL && q < pt->n; q++)
		if (json_array_append_new(pts, json_pack("[fff]", pt->x[3 * q],
				gb_bif_beta(j, pt->x[3 * q + 1]), pt->x[3 * q + 2])) != 0)
			goto out;
	if (item == NULL || pts == NULL ||
	    json_object_set_new(item, "index", json_integer((json_int_t)v)) != 0 ||
	    json_object_set_new(item, "value", json_real(j->sweep.values[v])) != 0 ||
	    json_object_set_new(item, "period", json_integer(pt->period)) != 0 ||
	    json_object_set_new(item, "winding", json_real(pt->winding)) != 0 ||
	    json_object_set(item, "points", pts) != 0 ||
	    (j->lyapunov && json_object_set_new(item, "lyapunov_max", json_real(pt->lmax)) != 0))
		goto out;
	gb_report_item(progress, ctx, item);
out:
	json_decref(item);
	json_decref(pts);
}

/* gb_kind.report_task: every value of a finished task, as the task reports them. */
static void gb_bif_report_task(const void *spec, size_t i, const void *out,
			       gb_progress_fn progress, void *ctx)
{
	const gb_bif_out *o = out;
	size_t k;

	(void)i;
	for (k = 0; k < o->count; k++)
		gb_bif_report(spec, o, k, progress, ctx);
}

static gb_status gb_bif_task(const void *spec, size_t i, gb_progress_fn progress, void *ctx,
			     void **out, gb_problem *p)
{
	const gb_bif_job *j = spec;
	gb_bif_out *o = calloc(1, sizeof *o);
	gb_bif_prog bp = { progress, ctx, 0, 1, 1, 0 };
	double x[3];
	gb_status rc = GB_OK;
	size_t k;

	*out = NULL;
	if (o == NULL)
		goto nomem;
	o->first = j->sweep.follow ? 0 : i;
	o->count = j->sweep.follow ? j->sweep.count : 1;
	if (gb_bif_batched(j)) {
		o->first = i * GB_BIF_GROUP;
		o->count = j->sweep.count - o->first < GB_BIF_GROUP ? j->sweep.count - o->first
								   : GB_BIF_GROUP;
	}
	o->pts = calloc(o->count, sizeof *o->pts);
	if (o->pts == NULL)
		goto nomem;
	if (gb_bif_batched(j)) {
		gb_report_stage(progress, ctx, "sweep", gb_sweep_parameter_names[j->sweep.parameter],
				j->sweep.values[o->first]);
		rc = gb_bif_group(j, o, progress, ctx, p);
		if (rc != GB_OK) {
			gb_bif_out_free(o);
			return rc;
		}
		for (k = 0; k < o->count; k++)
			gb_bif_report(j, o, k, progress, ctx);
		*out = o;
		return GB_OK;
	}
	memcpy(x, j->initial, sizeof x);
	bp.n = o->count;
	for (k = 0; k < o->count && rc == GB_OK; k++) {
		bp.k = k;
		gb_report_stage(progress, ctx, "sweep", gb_sweep_parameter_names[j->sweep.parameter],
				j->sweep.values[o->first + k]);
		rc = gb_bif_value(j, j->sweep.values[o->first + k], x, &bp, &o->pts[k], p);
		if (rc == GB_OK)
			gb_bif_report(j, o, k, progress, ctx);
		if (rc == GB_OK && j->sweep.follow)  /* the branch goes on from here */
			memcpy(x, o->pts[k].x + 3 * (o->pts[k].n - 1), sizeof x);
	}
	if (rc != GB_OK) {
		gb_bif_out_free(o);
		return rc;
	}
	*out = o;
	return GB_OK;
nomem:
	gb_bif_out_free(o);
	gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
	return GB_ENOMEM;
}

/* beta into (-pi, pi] when wrapping. */
static double gb_bif_beta(const gb_bif_job *j, double b)
{
	double w;

	if (!j->wrap)
		return b;
	w = remainder(b, 2 * M_PI);
	return w == -M_PI ? M_PI : w;
}

/* The accuracy and cost blocks. */
static gb_status gb_bif_enc_acc(json_t *doc, const gb_bif_job *j, double errsum,
				unsigned long nfe, unsigned long steps, double wall, size_t n,
				unsigned long redone, const gb_bif_out *o0, gb_problem *p)
{
	json_t *acc = json_object(), *cost = json_object();
	const char *a = "/accuracy";
	gb_status rc = gb_enc_set_new(doc, "", "accuracy", acc, p);

	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "cost", cost, p);
	else
		json_decref(cost);
	if (rc != GB_OK)
		return rc;
	rc = gb_integrator_encode(acc, a, &j->integ, p);
	if (rc == GB_OK && gb_bif_batched(j) && o0 != NULL) {
		char b[224];

		snprintf(b, sizeof b, "dop853 (batched, %d lanes %s): groups of %d values in "
			 "lockstep, per-lane step control%s", o0->width, gb_batch_isa_str(o0->isa),
			 GB_BIF_GROUP, j->lyapunov ? "; the exponents too (batched tangent)" : "");
		rc = gb_enc_set_new(acc, a, "batched", json_string(b), p);
	}
	if (rc == GB_OK) {
		double st = gb_bif_settle_tol(j);
		char b[640];

		if (st > 0)
			snprintf(b, sizeof b, "early: a value's transient ends once its section "
				 "points have settled on a period-p cycle whose p-period map has "
				 "every multiplier below 0.9 in modulus, the linearised distance "
				 "of the sample to the whole transient's at most settle_tol = "
				 "min(period_tol, rtol) / 10 = %.3g (beyond the scatter of each "
				 "sample, its residual), at the whole transient's phase; the sample "
				 "then must have a period dividing p, else the whole transient is "
				 "run (transient_periods_used per value)", st);
		else
			snprintf(b, sizeof b, "full: every value runs transient_periods%s",
				 j->transient_exit == 0 ? (j->sweep.follow ? " (a torque: not "
				 "T-periodic in general)" : " (fixed mode)") : "");
		rc = gb_enc_set_new(acc, a, "transient_exit", json_string(b), p);
	}
	if (rc == GB_OK)
		rc = gb_enc_set_real(acc, a, "error_estimate", errsum, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(acc, a, "error_estimate_kind", json_string(
			"sum of local error estimates (max norm) over every value, not propagated; "
			"the period classification is checked against a second integrator and "
			"tolerance in the test suite"), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(acc, a, "period_rule", json_string(
			"smallest p in 1, 2, 3, ..., period_max with |P(i+p) - P(i)| < period_tol "
			"for every sample pair p apart (max norm, beta modulo 2 pi), so no divisor "
			"of p repeats; period_max = min(64, floor(sample_periods / 2)), two "
			"repetitions of p in the sample; 0 when none (period_reason says why)"), p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(cost, "/cost", "wall_s", wall, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(cost, "/cost", "rhs_evals", json_integer((json_int_t)nfe), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(cost, "/cost", "steps", json_integer((json_int_t)steps), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(cost, "/cost", "tasks", json_integer((json_int_t)n), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(cost, "/cost", "transient_redone",
				    json_integer((json_int_t)redone), p);
	return rc;
}

/* What the reduce gathers from the tasks besides the points (freed by gb_bif_sums_clear). */
typedef struct gb_bif_sums {
	double *resid, *wind, *lmax, *lerr;  /* per value (nv each) */
	json_t *per, *why, *num, *den;       /* per value: period, reason, turns, period */
	json_t *tru;                         /* per value: transient periods integrated */
	unsigned long nfe, steps;            /* over every value */
	unsigned long redone;                /* values whose early end was undone */
	double wall, errsum;
} gb_bif_sums;

static void gb_bif_sums_clear(gb_bif_sums *u)
{
	free(u->resid);
	free(u->wind);
	free(u->lmax);
	free(u->lerr);
	json_decref(u->per);
	json_decref(u->why);
	json_decref(u->num);
	json_decref(u->den);
	json_decref(u->tru);
}

/* kind, parameter, values: the members before the points. */
static gb_status gb_bif_enc_head(json_t *doc, const gb_bif_job *j, gb_problem *p)
{
	gb_status rc = gb_enc_set_new(doc, "", "kind", json_string("bifurcation"), p);

	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "parameter",
				    json_string(gb_sweep_parameter_names[j->sweep.parameter]), p);
	if (rc == GB_OK)
		rc = gb_enc_set_reals(doc, "", "values", j->sweep.values, j->sweep.count, p);
	return rc;
}

/* period .. cost: the members after the points. */
static gb_status gb_bif_enc_tail(json_t *doc, const gb_bif_job *j, const gb_bif_sums *u,
				 size_t n, const gb_bif_out *o0, gb_problem *p)
{
	size_t nv = j->sweep.count;
	gb_status rc;

	/* each array is shared with u (json_incref), which drops its own reference */
	rc = gb_enc_set_new(doc, "", "period", json_incref(u->per), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "period_reason", json_incref(u->why), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "period_max", json_integer(
			j->sample_periods / 2 < GB_SECTION_PERIOD_MAX ? j->sample_periods / 2
								 : GB_SECTION_PERIOD_MAX), p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(doc, "", "period_tol", j->period_tol, p);
	if (rc == GB_OK)
		rc = gb_enc_set_reals(doc, "", "residual", u->resid, nv, p);
	if (rc == GB_OK)
		rc = gb_enc_set_reals(doc, "", "winding", u->wind, nv, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "winding_numerator", json_incref(u->num), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "winding_denominator", json_incref(u->den), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "transient_periods_used", json_incref(u->tru), p);
	if (rc == GB_OK && j->lyapunov) {
		rc = gb_enc_set_reals(doc, "", "lyapunov_max", u->lmax, nv, p);
		if (rc == GB_OK)
			rc = gb_enc_set_reals(doc, "", "lyapunov_max_error", u->lerr, nv, p);
	}
	if (rc == GB_OK)
		rc = gb_bif_enc_acc(doc, j, u->errsum, u->nfe, u->steps, u->wall, n, u->redone,
				    o0, p);
	return rc;
}

/*
 * Gather the tasks' values into u and the points, value by value, either into the text
 * w as "[[[..],..],..]" (w != NULL) or into the tree pts. The points of a value, with
 * beta wrapped, exist only while they are written.
 */
static gb_status gb_bif_gather(const gb_bif_job *j, void *const *outs, size_t n,
			       gb_bif_sums *u, gb_enc_text *w, json_t *pts, gb_problem *p)
{
	gb_status rc = w != NULL ? gb_enc_text_add(w, "[", p) : GB_OK;
	size_t t, k, v = 0;

	for (t = 0; rc == GB_OK && t < n; t++) {
		const gb_bif_out *o = outs[t];

		for (k = 0; rc == GB_OK && k < o->count; k++, v++) {
			const gb_bif_point *pt = &o->pts[k];
			double *x = malloc(3 * (size_t)pt->n * sizeof *x + 1);
			json_t *rows = NULL;
			char base[48];
			long q;

			if (x == NULL) {
				rc = GB_ENOMEM;
				gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
				break;
			}
			for (q = 0; q < pt->n; q++) {
				x[3 * q] = pt->x[3 * q];
				x[3 * q + 1] = gb_bif_beta(j, pt->x[3 * q + 1]);
				x[3 * q + 2] = pt->x[3 * q + 2];
			}
			snprintf(base, sizeof base, "/points/%zu", v);
			if (w != NULL) {
				if (v > 0)
					rc = gb_enc_text_add(w, ",", p);
				if (rc == GB_OK)
					rc = gb_enc_text_rows3(w, x, (size_t)pt->n, base, p);
			} else {
				rc = gb_enc_rows3(x, (size_t)pt->n, base, &rows, p);
			}
			free(x);
			if (rc == GB_OK && ((w == NULL && json_array_append_new(pts, rows) != 0) ||
					    json_array_append_new(u->per, json_integer(pt->period)) != 0 ||
					    json_array_append_new(u->why, json_string(
						    gb_section_reason_str(pt->reason))) != 0 ||
					    json_array_append_new(u->num, json_integer(pt->turns)) != 0 ||
					    json_array_append_new(u->tru, json_integer(pt->transient)) != 0 ||
					    json_array_append_new(u->den, json_integer(pt->period)) != 0)) {
				rc = GB_ENOMEM;
				gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
			}
			u->resid[v] = pt->residual;
			u->wind[v] = pt->winding;
			u->lmax[v] = pt->lmax;
			u->lerr[v] = pt->lerr;
			u->nfe += pt->nfe;
			u->steps += pt->steps;
			u->wall += pt->wall_s;
			u->errsum += pt->err_sum;
			u->redone += (unsigned long)pt->redone;
		}
	}
	if (rc == GB_OK && w != NULL)
		rc = gb_enc_text_add(w, "]", p);
	return rc;
}

/* An upper bound of the text: 2 + 3 x 25 bytes a point, 128 bytes a value, 64 KB. */
static size_t gb_bif_text_bound(const gb_bif_job *j, void *const *outs, size_t n)
{
	size_t t, k, b = 65536 + 128 * j->sweep.count;

	for (t = 0; t < n; t++)
		for (k = 0; k < ((const gb_bif_out *)outs[t])->count; k++)
			b += 2 + (3 * 25 + 2) * (size_t)((const gb_bif_out *)outs[t])->pts[k].n;
	return b;
}

/*
 * The result, in one of two ways that give the same bytes. The text (the kind's reduce):
 * the points, up to 5e6 section points (1.5e7 numbers), written straight into it
 * (encode_text.c), the members before and after them built as trees and spliced in. The
 * tree (gb_bif_reduce_tree, the reference of tests/api/test_stream.c): the whole document
 * as one tree, dumped.
 */
static gb_status gb_bif_reduce_as(const gb_bif_job *j, void *const *outs, size_t n,
				  int as_text, char **result, size_t *len, gb_problem *p)
{
	size_t nv = j->sweep.count;
	gb_bif_sums u = { 0 };
	json_t *doc = json_object(), *head = json_object(), *pts = json_array();
	gb_enc_text w;
	gb_status rc = GB_OK;

	gb_enc_text_init(&w);
	u.resid = calloc(nv, sizeof *u.resid);
	u.wind = calloc(nv, sizeof *u.wind);
	u.lmax = calloc(nv, sizeof *u.lmax);
	u.lerr = calloc(nv, sizeof *u.lerr);
	u.per = json_array();
	u.why = json_array();
	u.num = json_array();
	u.den = json_array();
	u.tru = json_array();
	if (!u.resid || !u.wind || !u.lmax || !u.lerr || !u.per || !u.why || !u.num ||
	    !u.den || !u.tru || !doc || !head || !pts) {
		rc = GB_ENOMEM;
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		goto out;
	}
	if (as_text) {
		rc = gb_enc_text_reserve(&w, gb_bif_text_bound(j, outs, n), p);
		if (rc == GB_OK)
			rc = gb_bif_enc_head(head, j, p);
		if (rc == GB_OK)
			rc = gb_enc_text_json(&w, head, GB_ENC_OPEN, p);
		if (rc == GB_OK)
			rc = gb_enc_text_add(&w, ",\"points\":", p);
		if (rc == GB_OK)
			rc = gb_bif_gather(j, outs, n, &u, &w, NULL, p);
		if (rc == GB_OK)
			rc = gb_bif_enc_tail(doc, j, &u, n,
					     n > 0 ? (const gb_bif_out *)outs[0] : NULL, p);
		if (rc == GB_OK)
			rc = gb_enc_text_add(&w, ",", p);
		if (rc == GB_OK)
			rc = gb_enc_text_json(&w, doc, GB_ENC_REST, p);
		if (rc == GB_OK)
			rc = gb_enc_text_take(&w, result, len, p);
		goto out;
	}
	rc = gb_bif_gather(j, outs, n, &u, NULL, pts, p);
	if (rc == GB_OK)
		rc = gb_bif_enc_head(doc, j, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "points", json_incref(pts), p);
	if (rc == GB_OK)
		rc = gb_bif_enc_tail(doc, j, &u, n, n > 0 ? (const gb_bif_out *)outs[0] : NULL,
				     p);
	if (rc == GB_OK)
		rc = gb_enc_dump(doc, result, len, p);
out:
	gb_enc_text_clear(&w);
	json_decref(doc);
	json_decref(head);
	json_decref(pts);
	gb_bif_sums_clear(&u);
	return rc;
}

static gb_status gb_bif_reduce(const void *spec, void *const *outs, size_t n, char **result,
			       size_t *len, gb_problem *p)
{
	return gb_bif_reduce_as(spec, outs, n, 1, result, len, p);
}

gb_status gb_bif_reduce_tree(const void *spec, void *const *outs, size_t n, char **result,
			     size_t *len, gb_problem *p)
{
	return gb_bif_reduce_as(spec, outs, n, 0, result, len, p);
}

/* The output as bytes (wire.c): the gb_bif_out, then each point and its section states. */
static gb_status gb_bif_encode(const void *spec, const void *out, gb_wire *w)
{
	const gb_bif_out *o = out;
	size_t k;

	(void)spec;
	gb_wire_put(w, o, sizeof *o);
	for (k = 0; k < o->count; k++) {
		gb_wire_put(w, &o->pts[k], sizeof o->pts[k]);
		if (o->pts[k].n > 0)
			gb_wire_put(w, o->pts[k].x, 3 * (size_t)o->pts[k].n * sizeof(double));
	}
	return w->failed ? GB_ENOMEM : GB_OK;
}

static gb_status gb_bif_decode(const void *spec, size_t i, gb_wire_rd *r, void **out)
{
	const gb_bif_job *j = spec;
	gb_bif_out *o = calloc(1, sizeof *o);
	size_t k;

	*out = NULL;
	if (o == NULL)
		return GB_ENOMEM;
	if (gb_wire_get(r, o, sizeof *o)) {
		free(o);
		return GB_EINVAL;
	}
	o->pts = NULL;
	if (o->count > j->sweep.count || o->first > j->sweep.count - o->count ||
	    (!j->sweep.follow && o->first < i) || !gb_wire_has(r, o->count, sizeof *o->pts)) {
		free(o);
		return GB_EINVAL;
	}
	o->pts = calloc(o->count ? o->count : 1, sizeof *o->pts);
	if (o->pts == NULL) {
		free(o);
		return GB_ENOMEM;
	}
	for (k = 0; k < o->count; k++) {
		gb_bif_point *pt = &o->pts[k];

		if (gb_wire_get(r, pt, sizeof *pt))
			goto bad;
		pt->x = NULL;
		if (pt->n < 0 || !gb_wire_has(r, 3 * (size_t)pt->n, sizeof(double)))
			goto bad;
		if (pt->n == 0)
			continue;
		pt->x = malloc(3 * (size_t)pt->n * sizeof(double));
		if (pt->x == NULL) {
			gb_bif_out_free(o);
			return GB_ENOMEM;
		}
		gb_wire_get(r, pt->x, 3 * (size_t)pt->n * sizeof(double));
	}
	*out = o;
	return GB_OK;
bad:
	for (; k < o->count; k++)
		o->pts[k].x = NULL;
	gb_bif_out_free(o);
	return GB_EINVAL;
}

const gb_kind gb_kind_bifurcation = {
	.name = "bifurcation",
	.spec_size = sizeof(gb_bif_job),
	.parse = gb_bif_parse,
	.doc = "Section points, their period and winding over a sweep of one model "
	       "parameter (the paper's Figs 2 and 3), optionally with the largest Lyapunov "
	       "exponent: one attractor's branch (follow) or every value from the same start "
	       "(fixed, values in parallel).",
	.fields = gb_bifurcation_rows,
	.clear = gb_bif_clear,
	.ntasks = gb_bif_ntasks,
	.run_task = gb_bif_task,
	.free_task = gb_bif_out_free,
	.reduce = gb_bif_reduce,
	.task_size = sizeof(gb_bif_out),
	.encode_task = gb_bif_encode,
	.decode_task = gb_bif_decode,
	.report_task = gb_bif_report_task,
};
