/*
 * control.c: the control job (issue 13, CONTROL.md): the uncontrolled and the
 * controlled run side by side (core/control.h), or the largest exponent and the
 * effort against one strategy parameter (scan mode, the paper's Figs 18-19); for
 * delayed feedback the target analysis; and the judgement. The spec: control_spec.c.
 *
 * Tasks. Single mode: task 0 the uncontrolled run, task 1 the controlled run. Scan
 * mode: task 0 the uncontrolled run (the reference exponent), task 1 + i the controlled
 * run at the i-th scan value; or, when the rows go batched (an open-loop strategy with
 * the tangent exponent and dop853: gb_control_batch_supported), task 1 + g the values
 * g G .. g G + G - 1 (G = GB_CTL_GROUP) as the lanes of one gb_control_batch_run, each
 * lane's numbers its own. Each task is core calls from the spec alone, so the result
 * does not depend on the number of workers or on the order tasks ran in. A task's
 * output has a byte form (gb_ctl_encode: its runs' structs and arrays), so the runs of
 * a control job are units of `gimbal run --mpi` and records of the daemon's restarts.
 *
 * Target analysis (delayed feedback only; every task that needs it does it itself, so
 * that no task waits for another: a shooting on one period costs a few of the run's
 * thousands of periods). The unstable periodic orbit of the uncontrolled system by
 * Newton on the q-th stroboscopic map (core/shooting.h, gb_shooting_run_minimal: of
 * minimal period q) from target.guess (a given state, an ihb job's first section
 * point, or the uncontrolled state at switch-on), integrated at rtol 1e-12; its Floquet
 * multipliers are the eigenvalues of the monodromy there. The odd-number limitation
 * (Nakajima 1997, for forced systems): an odd number of real multipliers > 1 cannot be
 * stabilised by delayed feedback with a constant gain, for any K. Such a job is a done
 * result (not a 422: whether the limitation applies is known only after the shooting,
 * which is numerics, and numerics never run while a request is parsed) whose judgement
 * says infeasible and why; a scan is then not run (its rows return at once, their
 * numbers null, "skipped": true), and in single mode the controlled run is still made,
 * as the evidence. The distance of the orbit reached: max-norm (beta modulo 2 pi) from
 * each of the controlled run's last q section points to the nearest of the target's q.
 *
 * Judgement (GB_CTL_* thresholds below; each check with its numbers in words):
 *   exponent   the controlled largest exponent below zero beyond twice its error
 *              (max of the block standard error and the start-up bias): "negative";
 *              above zero likewise: "positive" (chaos); else "not resolved";
 *   effort     feedback (delayed feedback, bang-bang): the RMS over the last periods
 *              below GB_CTL_EFFORT_FALL of the largest RMS of the first periods after
 *              switch-on (non-invasive: it falls towards zero);
 *   orbit      delayed feedback: distance to the target <= GB_CTL_ON_TARGET;
 *   settled    the section points repeat (core's settle test, 1e-6);
 *   adaptive   mu settled (drift over the last period <= GB_CTL_MU_DRIFT), and the
 *              uncontrolled system at fixed mu* from the controlled run's end keeps the
 *              orbit reached (distance <= GB_CTL_ON_TARGET after GB_CTL_MU_CHECK_PERIODS);
 *   bang-bang  the switching fraction of the last period 0 or at most a third of the
 *              first's, and max |e| over the last periods <= delta (1 + 1e-5).
 * Controlled: every check that applies passes (no exponent when "exponent": false:
 * then settled and the strategy's own checks decide).
 */
#include "api/control.h"

#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/control.h"
#include "core/shooting.h"

#define GB_CTL_EFFORT_FALL 1e-3       /* effort last / early below this: falls to zero */
#define GB_CTL_ON_TARGET 1e-5         /* distance to the target orbit, max-norm */
#define GB_CTL_MU_DRIFT 1e-6          /* |mu drift| over the last period, relative */
#define GB_CTL_MU_CHECK_PERIODS 50    /* periods of the fixed-mu* check */
#define GB_CTL_EARLY_PERIODS 5        /* "the first periods" of the effort trend */
#define GB_CTL_TARGET_RTOL 1e-12      /* the shooting's tolerance (as the ihb kind's) */
#define GB_CTL_REAL_IM 1e-9           /* |im| <= this |mu|: a real multiplier */
#define GB_CTL_GUESS_TRIES 10         /* section states tried as the default guess */
#define GB_CTL_E_TOL 1e-5             /* bang-bang: |e| <= delta to this, relative */
#define GB_CTL_GROUP 8                /* scan rows of a batched task (AVX-512's lanes) */

/* ---- what a task found ---------------------------------------------------------------- */

typedef struct gb_ctl_target {
	int done;                 /* the analysis ran */
	int found;                /* Newton converged onto an orbit of minimal period q */
	char why[320];            /* when not found */
	double guess[3];          /* Newton's start */
	int q;                    /* period q T */
	long winding;             /* turns of beta per q T */
	double section[3 * GB_SHOOTING_Q_MAX]; /* its q section points */
	double mult[3][2];        /* Floquet multipliers, largest first */
	int real_above_one;       /* real multipliers > 1 */
	int unstable;             /* multipliers of modulus > 1 */
	int odd;                  /* odd-number limited */
	double residual;          /* |F| at the orbit */
	int iterations, tries;    /* Newton steps, runs */
	gb_ode_stats stats;       /* cost */
	double wall_s;
} gb_ctl_target;

typedef struct gb_ctl_out {
	int ran;                  /* r holds a run (0: a skipped scan row) */
	gb_control_result r;      /* the run */
	gb_ctl_target tg;         /* delayed feedback: the target analysis */
	int has_mu_check;         /* adaptive: the fixed-mu* check ran */
	double mu_check_distance; /* ... its distance */
	unsigned long mu_check_nfe;
} gb_ctl_out;

/* ---- core specs ------------------------------------------------------------------------- */

/* The core's spec of a run: controlled (with scan value index sv, or -1) or not. */
static void gb_ctl_core_spec(const gb_ctl_job *j0, int controlled, long sv,
			     gb_control_spec *s)
{
	gb_ctl_job j = *j0;
	gb_control_strategy *c = &s->strategy;
	double T = gb_model_period(&j0->model);

	if (sv >= 0)
		*gb_ctl_scan_member(&j, j.scan_param) = j.scan_values[sv];
	memset(s, 0, sizeof *s);
	s->model = j.model;
	s->torque = j.torque;
	memcpy(s->initial, j.initial, sizeof s->initial);
	c->kind = controlled ? (gb_control_kind)(j.strategy + 1) : GB_CONTROL_NONE;
	c->t_on = (double)j.t_on_periods * T;
	c->value = j.value;
	c->amplitude = j.amplitude;
	c->omega = j.omega;
	c->phase = j.phase;
	c->frequency = j.frequency;
	c->where = (gb_control_dither_where)j.where;
	c->averaged = j.averaged;
	c->gain = j.gain;
	c->delay = j.delay_periods * T;
	c->memory = j.memory;
	c->output = j.output;
	c->channel = (gb_control_channel)j.channel;
	c->parameter = (gb_control_param)j.adapt_parameter;
	c->epsilon = j.epsilon;
	c->G = (gb_control_g)j.G;
	c->target = j.x_s;
	c->sampled = j.sampled;
	c->threshold = j.threshold;
	c->release = j.release;
	c->rates = j.strategy == GB_CTL_BANG && j.law == 1;
	s->periods = j.periods;
	s->transient_periods = 0;
	s->max_points = j.has_scan ? 0 : (size_t)j.max_points;
	s->last_periods = j.periods - j.transient_periods;
	s->exponent = j.exponent;
	s->exp_method = (gb_control_exp_method)j.exp_method;
	s->exponent_periods = j.periods - j.transient_periods;
	s->method = j.integ.method;
	s->ode = j.integ.ode;
}

/* ---- target analysis ------------------------------------------------------------------- */

static double gb_ctl_dist(const double *a, const double *b)
{
	return fmax(fabs(a[0] - b[0]), fmax(fabs(remainder(a[1] - b[1], 2 * M_PI)),
					    fabs(a[2] - b[2])));
}

/* One Newton run (minimal period q) from tg->guess into res; GB_OK, GB_ENOCONV-like
 * failures as returned. */
static gb_status gb_ctl_shoot(const gb_ctl_job *j, const gb_ode_opts *ode, gb_ctl_target *tg,
			      gb_progress_fn progress, void *ctx, gb_shooting_result *res,
			      gb_error *err)
{
	gb_shooting_spec s;
	int period = 0, tries = 0;
	gb_status rc;

	memset(&s, 0, sizeof s);
	memset(res, 0, sizeof *res);
	s.model = j->model;
	s.torque = j->torque;      /* it must repeat with q T (gb_shooting_torque_fits) */
	s.q = j->target_q;
	s.t0_periods = 0;
	memcpy(s.guess, tg->guess, sizeof s.guess);
	s.winding_given = j->target_winding_given;
	s.winding = j->target_winding;
	s.tol = j->target_tol;
	s.max_iter = j->target_max_iter;
	s.method = &gb_stepper_dop853;
	s.ode = *ode;
	rc = gb_shooting_run_minimal(&s, progress, ctx, res, &period, &tries, err);
	tg->tries += tries;
	tg->stats.nfe += res->stats.nfe;
	tg->stats.accepted += res->stats.accepted;
	tg->stats.rejected += res->stats.rejected;
	tg->wall_s += res->wall_s;
	return rc;
}

/*
 * The target: Newton from target.guess; without one, from the uncontrolled run's state
 * at switch-on, and when Newton fails there from the section states after it, one
 * period at a time (at most GB_CTL_GUESS_TRIES of them: a chaotic attractor passes near
 * its embedded orbits, and one of the next states is near enough).
 */
static gb_status gb_ctl_target_run(const gb_ctl_job *j, gb_progress_fn progress, void *ctx,
				   gb_ctl_target *tg, gb_error *err)
{
	gb_progress_span sp = { progress, ctx, 0, 0.2 };
	gb_shooting_result res;
	gb_ode_opts ode = j->integ.ode;
	gb_status rc = GB_OK;
	int k, attempt, attempts = j->has_guess ? 1 : GB_CTL_GUESS_TRIES;

	memset(tg, 0, sizeof *tg);
	memset(&res, 0, sizeof res);
	tg->done = 1;
	tg->q = j->target_q;
	ode.rtol = GB_CTL_TARGET_RTOL;
	ode.atol = GB_CTL_TARGET_RTOL / 100;
	ode.hmax = 0;
	if (j->has_guess) {
		memcpy(tg->guess, j->guess, sizeof tg->guess);
	} else {   /* the uncontrolled state at switch-on (t_on_periods >= 1 here) */
		double ends[6];

		rc = gb_shooting_orbit(&j->model, j->integ.method, &j->integ.ode, j->initial,
				       (int)j->t_on_periods, 2, ends, gb_progress_span_of(&sp),
				       &sp, err);
		if (rc != GB_OK)
			return rc;
		memcpy(tg->guess, ends + 3, sizeof tg->guess);
	}
	for (attempt = 0; attempt < attempts; attempt++) {
		sp.lo = 0.2 + 0.8 * attempt / attempts;
		sp.hi = 0.2 + 0.8 * (attempt + 1) / attempts;
		if (attempt > 0) {   /* the next section state of the uncontrolled run */
			double ends[6];

			gb_shooting_result_clear(&res);
			rc = gb_shooting_orbit(&j->model, j->integ.method, &j->integ.ode,
					       tg->guess, 1, 2, ends, NULL, NULL, err);
			if (rc != GB_OK)
				return rc;
			memcpy(tg->guess, ends + 3, sizeof tg->guess);
		}
		rc = gb_ctl_shoot(j, &ode, tg, gb_progress_span_of(&sp), &sp, &res, err);
		if (rc == GB_OK || rc == GB_ECANCELED || rc == GB_ENOMEM)
			break;
	}
	if (rc == GB_ECANCELED || rc == GB_ENOMEM) {
		gb_shooting_result_clear(&res);
		return rc;
	}
	if (rc != GB_OK) {
		snprintf(tg->why, sizeof tg->why, "shooting found no orbit of minimal period "
			 "%d T from %s (%s: %.200s)", j->target_q, j->has_guess ? "the guess" :
			 "the state at switch-on nor the next ones", gb_status_str(rc),
			 err->msg[0] ? err->msg : "no convergence");
		gb_shooting_result_clear(&res);
		memset(err, 0, sizeof *err);
		return GB_OK;
	}
	tg->found = 1;
	tg->winding = res.winding;
	memcpy(tg->section, res.section, 3 * (size_t)tg->q * sizeof(double));
	memcpy(tg->mult, res.mult, sizeof tg->mult);
	tg->residual = res.residual;
	tg->iterations = res.iterations;
	for (k = 0; k < 3; k++) {
		double re = res.mult[k][0], im = res.mult[k][1], mod = hypot(re, im);

		if (mod > 1)
			tg->unstable++;
		if (fabs(im) <= GB_CTL_REAL_IM * mod && re > 1)
			tg->real_above_one++;
	}
	tg->odd = tg->real_above_one % 2 == 1;
	gb_shooting_result_clear(&res);
	return GB_OK;
}

/* Max over the last q section points of r of the distance to the nearest target point
 * (window: over every point of the measured window instead). */
static double gb_ctl_target_distance(const gb_ctl_job *j, const gb_control_result *r,
				     const gb_ctl_target *tg, int window)
{
	size_t n = r->n_section, w = (size_t)(j->periods - j->transient_periods);
	size_t m = window ? w : (size_t)tg->q, i;
	double d = 0;
	int k;

	if (m > n)
		m = n;
	for (i = n - m; i < n; i++) {
		double best = INFINITY;

		for (k = 0; k < tg->q; k++)
			best = fmin(best, gb_ctl_dist(r->section_x + 3 * i, tg->section + 3 * k));
		d = fmax(d, best);
	}
	return d;
}

/* ---- the adaptive check: the uncontrolled system at fixed mu* ------------------------ */

/*
 * q as seen from a clock restarted at tau = dt: m'(tau) = m(tau + dt). A square wave
 * whose switch-on is past restarts at 0 (the spec check asks for a whole cycle there).
 */
static void gb_ctl_torque_shift(gb_torque *q, double dt)
{
	if (q->kind == GB_TORQUE_PERIODIC)
		q->phase = remainder(q->phase + q->omega * dt, 2 * M_PI);
	q->t_on = fmax(0, q->t_on - dt);
}

static gb_status gb_ctl_mu_check(const gb_ctl_job *j, gb_ctl_out *o, gb_progress_fn progress,
				 void *ctx, gb_error *err)
{
	gb_control_spec s;
	gb_control_result r;
	gb_status rc;
	double *mu;
	size_t n = o->r.n_section, i, m = GB_CTL_MU_CHECK_PERIODS / 5;

	gb_ctl_core_spec(j, 0, -1, &s);
	mu = j->adapt_parameter == 0 ? &s.model.gamma : j->adapt_parameter == 1 ?
	     &s.model.k1 : &s.model.k2;
	*mu = o->r.mu_star;
	memcpy(s.initial, o->r.end, sizeof s.initial);
	s.strategy.t_on = 0;
	gb_ctl_torque_shift(&s.torque, (double)(j->t_on_periods + j->periods) *
			    gb_model_period(&j->model));
	s.periods = GB_CTL_MU_CHECK_PERIODS;
	s.last_periods = 1;
	s.exponent = 0;
	s.exponent_periods = 0;
	s.max_points = 0;
	memset(&r, 0, sizeof r);
	if (gb_model_check(&s.model, err) != GB_OK) {   /* mu* left the physical range */
		o->has_mu_check = 1;
		o->mu_check_distance = INFINITY;
		memset(err, 0, sizeof *err);
		return GB_OK;
	}
	rc = gb_control_run(&s, progress, ctx, &r, err);
	if (rc != GB_OK)
		return rc;
	/* the last points of the fixed system against the nearest of the controlled run's
	 * last m (any phase of a period up to m) */
	o->has_mu_check = 1;
	o->mu_check_distance = 0;
	for (i = r.n_section - m; i < r.n_section; i++) {
		double best = INFINITY;
		size_t k;

		for (k = n - m; k < n; k++)
			best = fmin(best, gb_ctl_dist(r.section_x + 3 * i, o->r.section_x + 3 * k));
		o->mu_check_distance = fmax(o->mu_check_distance, best);
	}
	o->mu_check_nfe = r.stats.nfe;
	gb_control_result_clear(&r);
	return GB_OK;
}

/* ---- tasks ---------------------------------------------------------------------------- */

/*
 * A task's runs: task 0 the uncontrolled run; single mode task 1 the controlled run;
 * scan mode task 1 + g scan rows [g G, g G + count) with G = GB_CTL_GROUP when the
 * rows go batched (gb_ctl_batched), else one row a task. Run r is the uncontrolled one
 * (r = 0) or the controlled one at scan row r - 1.
 */
typedef struct gb_ctl_task_out {
	size_t first;             /* its first run */
	size_t count;             /* runs */
	int batched;              /* the runs were the lanes of one batched tangent run */
	gb_batch_isa isa;         /* batched: the path */
	gb_ctl_out *row;          /* count runs */
} gb_ctl_task_out;

static void gb_ctl_task_free(void *p)
{
	gb_ctl_task_out *t = p;
	size_t k;

	if (t == NULL)
		return;
	for (k = 0; t->row != NULL && k < t->count; k++)
		gb_control_result_clear(&t->row[k].r);
	free(t->row);
	free(t);
}

/* Whether scan rows run batched: an open-loop strategy the batched rows take (from the
 * spec alone, so the task list does not depend on the machine). */
static int gb_ctl_batched(const gb_ctl_job *j)
{
	gb_control_spec s;

	if (!j->has_scan || (j->strategy != GB_CTL_CONSTANT && j->strategy != GB_CTL_PERIODIC &&
			     j->strategy != GB_CTL_DITHER))
		return 0;
	gb_ctl_core_spec(j, 1, 0, &s);
	return gb_control_batch_supported(&s);
}

static size_t gb_ctl_ntasks(const void *spec)
{
	const gb_ctl_job *j = spec;
	size_t n = (size_t)j->scan_count;

	if (!j->has_scan)
		return 2;
	return 1 + (gb_ctl_batched(j) ? (n + GB_CTL_GROUP - 1) / GB_CTL_GROUP : n);
}

/* The runs of task i: *first and *count. */
static void gb_ctl_task_runs(const gb_ctl_job *j, size_t i, size_t *first, size_t *count)
{
	size_t n = (size_t)j->scan_count;

	*first = i;
	*count = 1;
	if (i > 0 && gb_ctl_batched(j)) {
		*first = 1 + (i - 1) * GB_CTL_GROUP;
		*count = n - (*first - 1) < GB_CTL_GROUP ? n - (*first - 1) : GB_CTL_GROUP;
	}
}

/*
 * A run's progress that also tells the task's sink (gb_report_stage, gb_report_period)
 * the stage and the forcing period reached: gb_control_run reports tau / t_end with t_end
 * whole periods from 0, so the period is the fraction times them.
 */
typedef struct gb_ctl_watch {
	gb_progress_fn fn;     /* where the fraction goes (may be NULL) */
	void *ctx;
	gb_progress_fn rfn;    /* the task's own pair, by which the sink is found */
	void *rctx;
	const char *stage;     /* the run's stage */
	const char *param;     /* a scan's parameter (NULL: none) */
	double value;          /* its value */
	double periods;        /* the run's t_end in forcing periods (0: no period) */
} gb_ctl_watch;

static int gb_ctl_watch_fn(double f, void *ctx)
{
	const gb_ctl_watch *w = ctx;

	gb_report_stage(w->rfn, w->rctx, w->stage, w->param, w->value);
	if (w->periods > 0)
		gb_report_period(w->rfn, w->rctx, f * w->periods);
	return w->fn != NULL ? w->fn(f, w->ctx) : 0;
}

/* The forcing periods of a core control run: gb_control_run's t_end over T. */
static double gb_ctl_run_periods(const gb_control_spec *s)
{
	return (double)(lround(s->strategy.t_on / gb_model_period(&s->model)) + s->periods);
}

/* Run r (scalar) into o. */
static gb_status gb_ctl_run_one(const gb_ctl_job *j, size_t i, gb_progress_fn progress,
				void *ctx, gb_ctl_out *o, gb_problem *p)
{
	int controlled = i > 0, target = j->strategy == GB_CTL_DELAYED;
	int mu_check = controlled && j->strategy == GB_CTL_ADAPTIVE;
	gb_progress_span sp = { progress, ctx, 0, target ? 0.1 : 0 };
	gb_ctl_watch w = { gb_progress_span_of(&sp), &sp, progress, ctx, "target shooting",
			   NULL, 0, 0 };
	gb_control_spec s;
	gb_error err = {0};
	gb_status rc = GB_OK;

	if (j->has_scan && controlled) {
		w.param = gb_ctl_scan_names[j->scan_param];
		w.value = j->scan_values[i - 1];
	}
	if (target)
		rc = gb_ctl_target_run(j, gb_ctl_watch_fn, &w, &o->tg, &err);
	if (rc == GB_OK && !(target && j->has_scan && controlled && o->tg.found && o->tg.odd)) {
		gb_ctl_core_spec(j, controlled, j->has_scan && controlled ? (long)i - 1 : -1, &s);
		sp.lo = sp.hi;
		sp.hi = mu_check ? 0.95 : 1;
		w.stage = !controlled ? "uncontrolled run" : j->has_scan ? "scan" : "controlled run";
		w.periods = gb_ctl_run_periods(&s);
		rc = gb_control_run(&s, gb_ctl_watch_fn, &w, &o->r, &err);
		o->ran = rc == GB_OK;
	}
	if (rc == GB_OK && mu_check) {
		sp.lo = 0.95;
		sp.hi = 1;
		w.stage = "mu check";
		w.periods = GB_CTL_MU_CHECK_PERIODS;   /* from tau = 0, switched on at once */
		rc = gb_ctl_mu_check(j, o, gb_ctl_watch_fn, &w, &err);
	}
	if (rc != GB_OK)
		gb_core_failed(rc, &err, p);
	return rc;
}

/* Scan rows first - 1 .. first + count - 2 as the lanes of one batched run. */
static gb_status gb_ctl_run_batch(const gb_ctl_job *j, gb_ctl_task_out *t,
				  gb_progress_fn progress, void *ctx, gb_problem *p)
{
	gb_control_spec s[GB_CTL_GROUP];
	gb_control_result r[GB_CTL_GROUP];
	gb_error err = {0};
	gb_status rc;
	size_t k;

	for (k = 0; k < t->count; k++)
		gb_ctl_core_spec(j, 1, (long)(t->first + k) - 1, &s[k]);
	gb_report_stage(progress, ctx, "scan", gb_ctl_scan_names[j->scan_param],
			j->scan_values[t->first - 1]);
	rc = gb_control_batch_run(s, t->count, GB_BATCH_AUTO, progress, ctx, r, &t->isa, &err);
	if (rc != GB_OK)
		return gb_core_failed(rc, &err, p);
	for (k = 0; k < t->count; k++) {
		t->row[k].r = r[k];
		t->row[k].ran = 1;
	}
	t->batched = 1;
	return GB_OK;
}

static gb_status gb_ctl_task(const void *spec, size_t i, gb_progress_fn progress, void *ctx,
			     void **out, gb_problem *p)
{
	const gb_ctl_job *j = spec;
	gb_ctl_task_out *t = calloc(1, sizeof *t);
	gb_status rc = GB_OK;

	*out = NULL;
	if (t != NULL) {
		gb_ctl_task_runs(j, i, &t->first, &t->count);
		t->row = calloc(t->count, sizeof *t->row);
	}
	if (t == NULL || t->row == NULL) {
		gb_ctl_task_free(t);
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		return GB_ENOMEM;
	}
	if (i > 0 && gb_ctl_batched(j))
		rc = gb_ctl_run_batch(j, t, progress, ctx, p);
	else
		rc = gb_ctl_run_one(j, i, progress, ctx, &t->row[0], p);
	if (rc != GB_OK) {
		gb_ctl_task_free(t);
		return rc;
	}
	*out = t;
	return GB_OK;
}

/* ---- judgement ------------------------------------------------------------------------- */

typedef struct gb_ctl_verdict {
	int controlled;           /* every check that applies passed */
	int infeasible;           /* the odd-number limitation */
	int exp_sign;             /* -1 negative, +1 positive, 0 not resolved/none */
	double effort_ratio;      /* last / early (NAN: not a feedback) */
	double distance;          /* to the target (NAN: none) */
	char reason[1536];        /* in words */
	json_t *checks;           /* [{name, passed, detail}] (may be NULL) */
	int oom;                  /* a check could not be appended */
} gb_ctl_verdict;

static int gb_ctl_exp_sign(const gb_control_result *r)
{
	double e;

	if (!r->has_exponent)
		return 0;
	e = 2 * fmax(r->exponent_error, fabs(r->exponent_bias));
	return r->exponent + e < 0 ? -1 : r->exponent - e > 0 ? 1 : 0;
}

static void gb_ctl_add(gb_ctl_verdict *v, size_t *len, const char *name, int passed,
		       const char *fmt, ...) __attribute__((format(printf, 5, 6)));

static void gb_ctl_add(gb_ctl_verdict *v, size_t *len, const char *name, int passed,
		       const char *fmt, ...)
{
	char detail[512];
	va_list ap;

	va_start(ap, fmt);
	vsnprintf(detail, sizeof detail, fmt, ap);
	va_end(ap);
	if (!passed)
		v->controlled = 0;
	if (*len < sizeof v->reason)
		*len += (size_t)snprintf(v->reason + *len, sizeof v->reason - *len, "%s%s",
					 *len ? "; " : "", detail);
	if (v->checks != NULL &&
	    json_array_append_new(v->checks, json_pack("{s:s,s:b,s:s}", "name", name,
							"passed", passed, "detail", detail)) != 0)
		v->oom = 1;
}

/* The largest RMS of the first periods after switch-on. */
static double gb_ctl_early_effort(const gb_control_result *r)
{
	double m = 0;
	long k;

	for (k = 0; k < r->n_periods && k < GB_CTL_EARLY_PERIODS; k++)
		m = fmax(m, r->effort_rms[k]);
	return m;
}

/* Whether the controlled system is T-periodic (else its section points need not
 * repeat): a periodic torque with Omega a multiple of eta, a dither with a whole number
 * of cycles per T (to 1e-9). */
/* n is a whole number >= 1 (to 1e-9). */
static int gb_ctl_whole(double n)
{
	return n >= 1 - 1e-9 && fabs(n - round(n)) <= 1e-9 * n;
}

/* model.torque repeats with period T (none: yes). */
static int gb_ctl_torque_t_periodic(const gb_ctl_job *j)
{
	if (j->torque.kind == GB_TORQUE_PERIODIC)
		return gb_ctl_whole(j->torque.omega / j->model.eta);
	if (j->torque.kind == GB_TORQUE_SQUARE)
		return gb_ctl_whole(j->torque.frequency * gb_model_period(&j->model));
	return 1;
}

static int gb_ctl_t_periodic(const gb_ctl_job *j)
{
	double T = gb_model_period(&j->model), n;

	if (!gb_ctl_torque_t_periodic(j))
		return 0;
	if (j->strategy == GB_CTL_PERIODIC)
		n = j->omega / j->model.eta;
	else if (j->strategy == GB_CTL_DITHER && !j->averaged)
		n = j->frequency * T;
	else
		return 1;
	return n >= 1 - 1e-9 && fabs(n - round(n)) <= 1e-9 * n;
}

/* Bang-bang with law rates: u from the history's rate, a neutral delay equation. */
static int gb_ctl_neutral(const gb_ctl_job *j)
{
	return j->strategy == GB_CTL_BANG && j->law == 1;
}

static const char gb_ctl_no_exponent_why[] =
	"no exponent for bang_bang with law rates: u takes y'(tau - tau_d), the rate of "
	"the history, so the controlled system is a neutral delay equation, whose tangent "
	"needs the derivative of the delayed tangent and a saltation of it at every echo "
	"of a switch, which the core does not integrate (law relay has an exponent); "
	"judged by |e| and the switching fraction";

static void gb_ctl_judge(const gb_ctl_job *j, const gb_ctl_out *unc, const gb_ctl_out *ctl,
			 const gb_ctl_target *tg, gb_ctl_verdict *v)
{
	const gb_control_result *r = &ctl->r;
	size_t len = 0;
	int feedback = j->strategy == GB_CTL_DELAYED || j->strategy == GB_CTL_BANG;

	v->controlled = 1;
	v->infeasible = 0;
	v->effort_ratio = NAN;
	v->distance = NAN;
	v->reason[0] = '\0';
	v->exp_sign = gb_ctl_exp_sign(r);
	if (j->strategy == GB_CTL_DELAYED && tg->found && tg->odd) {
		v->infeasible = 1;
		gb_ctl_add(v, &len, "odd_number", 0, "infeasible: the target orbit has %d real "
			   "Floquet multiplier%s > 1 (an odd number), and such an orbit cannot "
			   "be stabilised by delayed feedback with a constant gain, for any K "
			   "(Nakajima's odd-number limitation): choose a target left by a period "
			   "doubling (a multiplier < -1)", tg->real_above_one,
			   tg->real_above_one == 1 ? "" : "s");
	}
	if (j->strategy == GB_CTL_DELAYED && !tg->found)
		gb_ctl_add(v, &len, "target", 0, "no target orbit: %s", tg->why);
	if (j->strategy == GB_CTL_DELAYED && tg->found && tg->unstable == 0)
		gb_ctl_add(v, &len, "target", 1, "the target orbit is stable already (largest "
			   "|multiplier| %.4g): the feedback has nothing to stabilise",
			   hypot(tg->mult[0][0], tg->mult[0][1]));
	if (!ctl->ran)
		return;
	if (unc != NULL && unc->r.has_exponent && j->exponent)
		gb_ctl_add(v, &len, "uncontrolled", 1, "uncontrolled: largest exponent %.4g +- "
			   "%.2g per tau (%s)", unc->r.exponent, unc->r.exponent_error,
			   gb_ctl_exp_sign(&unc->r) > 0 ? "chaotic" : gb_ctl_exp_sign(&unc->r) < 0
			   ? "not chaotic: a periodic attractor already" : "not resolved from 0");
	if (r->has_exponent)
		gb_ctl_add(v, &len, "exponent", v->exp_sign < 0, "controlled: largest exponent "
			   "%.4g +- %.2g per tau, %s", r->exponent, r->exponent_error,
			   v->exp_sign < 0 ? "negative beyond its error" : v->exp_sign > 0 ?
			   "positive beyond its error (still chaotic)" :
			   "not below zero beyond its error");
	if (gb_ctl_neutral(j) && j->exponent)
		gb_ctl_add(v, &len, "exponent", 1, "note: %s", gb_ctl_no_exponent_why);
	if (r->settled)
		gb_ctl_add(v, &len, "settled", 1, "the section points repeat from tau = %.6g "
			   "on", r->settle_time);
	else if (gb_ctl_neutral(j))
		gb_ctl_add(v, &len, "settled", 1, "note: the section points do not repeat (to "
			   "1e-6); the rates law holds e = y(tau) - y(tau - tau_d) within delta, "
			   "not the orbit to 1e-6: judged by |e| and the switching fraction");
	else if (gb_ctl_t_periodic(j))
		gb_ctl_add(v, &len, "settled", 0, "the section points do not repeat (to 1e-6)");
	else
		gb_ctl_add(v, &len, "settled", r->has_exponent, "the controlled system is not "
			   "T-periodic (the %s's period does not divide T), so its section "
			   "points need not repeat: %s", !gb_ctl_torque_t_periodic(j) ?
			   "model torque" : j->strategy == GB_CTL_DITHER ? "dither" : "torque",
			   r->has_exponent ? "judged by the exponent" :
			   "undecided without the exponent");
	if (feedback) {
		double early = gb_ctl_early_effort(r);

		v->effort_ratio = early > 0 ? r->effort_rms_last / early : 0;
		gb_ctl_add(v, &len, "effort", v->effort_ratio <= GB_CTL_EFFORT_FALL,
			   "effort: RMS %.3g over the last %ld periods against %.3g just after "
			   "switch-on (ratio %.3g: %s)", r->effort_rms_last, r->last_periods,
			   early, v->effort_ratio, v->effort_ratio <= GB_CTL_EFFORT_FALL ?
			   "falls towards zero, the control is non-invasive" :
			   "a residual effort stays");
	}
	if (j->strategy == GB_CTL_DELAYED && tg->found) {
		double dp = j->delay_periods;

		v->distance = gb_ctl_target_distance(j, r, tg, 0);
		gb_ctl_add(v, &len, "orbit", v->distance <= GB_CTL_ON_TARGET, "orbit reached: "
			   "%.3g from the target (max-norm over its last %d section points; %s)",
			   v->distance, tg->q, v->distance <= GB_CTL_ON_TARGET ? "on it" :
			   "not the target");
		if (fabs(dp / tg->q - round(dp / tg->q)) > 1e-12 || round(dp / tg->q) < 1)
			gb_ctl_add(v, &len, "delay", 1, "note: the delay %.17g T is not a "
				   "multiple of the target's period %d T, so the feedback does not "
				   "vanish on it", dp, tg->q);
	}
	if (j->strategy == GB_CTL_ADAPTIVE) {
		double drift = fabs(r->mu_drift) / fmax(1, fabs(r->mu_star));

		gb_ctl_add(v, &len, "mu_settled", drift <= GB_CTL_MU_DRIFT, "mu %s mu* = %.8g "
			   "(drift %.3g over the last period, ripple %.3g)", drift <=
			   GB_CTL_MU_DRIFT ? "settles to" : "does not settle: last period's mean",
			   r->mu_star, r->mu_drift, r->mu_ripple);
		if (ctl->has_mu_check)
			gb_ctl_add(v, &len, "mu_star_attractor", ctl->mu_check_distance <=
				   GB_CTL_ON_TARGET, "the uncontrolled system at fixed mu* %s "
				   "(distance %.3g after %d periods)", ctl->mu_check_distance <=
				   GB_CTL_ON_TARGET ? "keeps the attractor reached" :
				   "leaves the attractor reached", ctl->mu_check_distance,
				   GB_CTL_MU_CHECK_PERIODS);
		if (!j->sampled && j->output != 1)
			gb_ctl_add(v, &len, "mean_output", 1, "note: the continuous law reads "
				   "the period mean of %s, which every periodic orbit fixes by "
				   "its turns, not by mu (%s): an x_s away from it is never "
				   "reached, at it mu stops wherever an orbit is reached; output "
				   "beta reads the orbit", j->output == 0 ? "alpha_dot" : "beta_dot",
				   j->output == 0 ? "0 while k1 != 0, as dp/dtau = -k1 alpha_dot"
						  : "2 pi times beta's turns per period over T");
	}
	if (j->strategy == GB_CTL_BANG) {
		double sw = r->n_periods > 0 ? r->switching[r->n_periods - 1] : 1;

		double sw0 = r->n_periods > 0 ? r->switching[0] : 0;
		int within = r->e_max_last <= j->threshold * (1 + GB_CTL_E_TOL);

		gb_ctl_add(v, &len, "switching", sw == 0 || sw <= sw0 / 3, "switching fraction "
			   "%.3g in the last period (%.3g in the first: %s)", sw, sw0, sw == 0 ?
			   "silent" : sw <= sw0 / 3 ? "decays" : "does not decay");
		gb_ctl_add(v, &len, "within_threshold", within, "max |e| over the last periods "
			   "%.7g %s delta = %.7g (to %g relative: the switch times are located on "
			   "the dense output)", r->e_max_last, within ? "<=" : ">", j->threshold,
			   GB_CTL_E_TOL);
	}
	if (v->infeasible)
		v->controlled = 0;
}

/* ---- encoding --------------------------------------------------------------------------- */

/* obj[key] = v, or null when !has. */
static gb_status gb_ctl_real_or_null(json_t *obj, const char *base, const char *key,
				     double v, int has, gb_problem *p)
{
	return has ? gb_enc_set_real(obj, base, key, v, p)
		   : gb_enc_set_new(obj, base, key, json_null(), p);
}

/* obj[key] = rows3 of the n states of x. */
static gb_status gb_ctl_rows(json_t *obj, const char *base, const char *key, const double *x,
			     size_t n, gb_problem *p)
{
	char ptr[128];
	json_t *a = NULL;
	gb_status rc;

	snprintf(ptr, sizeof ptr, "%s/%s", base, key);
	rc = gb_enc_rows3(x, n, ptr, &a, p);
	return rc == GB_OK ? gb_enc_set_new(obj, base, key, a, p) : rc;
}

/* A run: its last section points, time history, exponent, end. */
static gb_status gb_ctl_enc_run(const gb_ctl_job *j, const gb_control_result *r,
				const char *base, json_t *doc, const char *key, gb_problem *p)
{
	json_t *o = json_object(), *sec = json_object(), *his = json_object();
	size_t m = (size_t)j->section_points, first;
	char b[64], bs[80], bh[80];
	gb_status rc;

	snprintf(b, sizeof b, "%s/%s", base, key);
	snprintf(bs, sizeof bs, "%s/section", b);
	snprintf(bh, sizeof bh, "%s/history", b);
	rc = gb_enc_set_new(doc, base, key, o, p);
	if (rc != GB_OK) {
		json_decref(sec);
		json_decref(his);
		return rc;
	}
	if (m > r->n_section)
		m = r->n_section;
	first = r->n_section - m;
	rc = gb_enc_set_new(o, b, "section", sec, p);
	if (rc == GB_OK)
		rc = gb_enc_set_reals(sec, bs, "t", r->section_t + first, m, p);
	if (rc == GB_OK)
		rc = gb_ctl_rows(sec, bs, "x", r->section_x + 3 * first, m, p);
	if (rc == GB_OK && r->n > 0) {
		rc = gb_enc_set_new(o, b, "history", his, p);
		his = NULL;
		if (rc == GB_OK)
			rc = gb_enc_set_reals(json_object_get(o, "history"), bh, "t", r->t, r->n, p);
		if (rc == GB_OK)
			rc = gb_ctl_rows(json_object_get(o, "history"), bh, "x", r->x, r->n, p);
	}
	json_decref(his);
	if (rc == GB_OK)
		rc = gb_ctl_real_or_null(o, b, "exponent", r->exponent, r->has_exponent, p);
	if (rc == GB_OK)
		rc = gb_ctl_real_or_null(o, b, "exponent_error", r->exponent_error,
					 r->has_exponent, p);
	if (rc == GB_OK)
		rc = gb_ctl_real_or_null(o, b, "exponent_bias", r->exponent_bias,
					 r->has_exponent, p);
	if (rc == GB_OK && !r->has_exponent && j->exponent && gb_ctl_neutral(j) &&
	    strcmp(key, "controlled") == 0)
		rc = gb_enc_set_new(o, b, "exponent_why", json_string(gb_ctl_no_exponent_why), p);
	if (rc == GB_OK)
		rc = gb_enc_set_reals(o, b, "end", r->end, 3, p);
	return rc;
}

static gb_status gb_ctl_enc_target(const gb_ctl_job *j, const gb_ctl_target *tg,
				   const gb_control_result *ctl, json_t *doc, gb_problem *p)
{
	json_t *o = json_object(), *mu;
	const char *b = "/target";
	gb_status rc = gb_enc_set_new(doc, "", "target", o, p);
	int k;

	if (rc == GB_OK)
		rc = gb_enc_set_new(o, b, "found", json_boolean(tg->found), p);
	if (rc == GB_OK)
		rc = gb_enc_set_reals(o, b, "guess", tg->guess, 3, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, b, "q", json_integer(tg->q), p);
	if (rc == GB_OK && !tg->found)
		return gb_enc_set_new(o, b, "why", json_string(tg->why), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, b, "winding", json_integer(tg->winding), p);
	if (rc == GB_OK)
		rc = gb_ctl_rows(o, b, "section", tg->section, (size_t)tg->q, p);
	if (rc == GB_OK) {
		mu = json_array();
		rc = gb_enc_set_new(o, b, "multipliers", mu, p);
		for (k = 0; rc == GB_OK && k < 3; k++) {
			char ptr[64];
			json_t *c = NULL;

			snprintf(ptr, sizeof ptr, "/target/multipliers/%d", k);
			rc = gb_enc_reals(tg->mult[k], 2, ptr, &c, p);
			if (rc == GB_OK && json_array_append_new(mu, c) != 0) {
				gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
				rc = GB_ENOMEM;
			}
		}
	}
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, b, "real_above_one", json_integer(tg->real_above_one), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, b, "unstable", json_integer(tg->unstable), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, b, "odd_number_limited", json_boolean(tg->odd), p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(o, b, "residual", tg->residual, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, b, "iterations", json_integer(tg->iterations), p);
	if (rc == GB_OK && ctl != NULL) {
		rc = gb_enc_set_real(o, b, "distance", gb_ctl_target_distance(j, ctl, tg, 0), p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(o, b, "distance_window",
					     gb_ctl_target_distance(j, ctl, tg, 1), p);
	}
	return rc;
}

static gb_status gb_ctl_enc_judgement(const gb_ctl_verdict *v, json_t *doc, gb_problem *p)
{
	json_t *o = json_object();
	const char *b = "/judgement";
	gb_status rc = gb_enc_set_new(doc, "", "judgement", o, p);

	if (rc == GB_OK && v->oom) {
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		return GB_ENOMEM;
	}
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, b, "controlled", json_boolean(v->controlled), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, b, "infeasible", json_boolean(v->infeasible), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, b, "reason", json_string(v->reason), p);
	if (rc == GB_OK && v->checks != NULL)
		rc = gb_enc_set_new(o, b, "checks", json_incref(v->checks), p);
	return rc;
}

/* The single mode's blocks beside the runs. */
static gb_status gb_ctl_enc_single(const gb_ctl_job *j, const gb_ctl_out *unc,
				   const gb_ctl_out *ctl, json_t *doc, gb_problem *p)
{
	const gb_control_result *r = &ctl->r;
	json_t *sig = json_object(), *eff = json_object(), *per = json_object();
	gb_status rc = gb_ctl_enc_run(j, &unc->r, "", doc, "uncontrolled", p);

	if (rc == GB_OK)
		rc = gb_ctl_enc_run(j, r, "", doc, "controlled", p);
	if (rc == GB_OK) {
		rc = gb_enc_set_new(doc, "", "signal", sig, p);
		sig = NULL;
	}
	if (rc == GB_OK)
		rc = gb_enc_set_reals(json_object_get(doc, "signal"), "/signal", "t", r->t, r->n, p);
	if (rc == GB_OK)
		rc = gb_enc_set_reals(json_object_get(doc, "signal"), "/signal", "u", r->u, r->n, p);
	if (rc == GB_OK) {
		rc = gb_enc_set_new(doc, "", "effort", eff, p);
		eff = NULL;
	}
	if (rc == GB_OK) {
		json_t *e = json_object_get(doc, "effort");

		rc = gb_enc_set_real(e, "/effort", "rms_last", r->effort_rms_last, p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(e, "/effort", "max_last", r->effort_max_last, p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(e, "/effort", "last_periods",
					    json_integer(r->last_periods), p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(e, "/effort", "early_rms", gb_ctl_early_effort(r), p);
		if (rc == GB_OK) {
			rc = gb_enc_set_new(e, "/effort", "per_period", per, p);
			per = NULL;
		}
		if (rc == GB_OK)
			rc = gb_enc_set_reals(json_object_get(e, "per_period"), "/effort/per_period",
					      "rms", r->effort_rms, (size_t)r->n_periods, p);
		if (rc == GB_OK)
			rc = gb_enc_set_reals(json_object_get(e, "per_period"), "/effort/per_period",
					      "max", r->effort_max, (size_t)r->n_periods, p);
	}
	json_decref(sig);
	json_decref(eff);
	json_decref(per);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "settled", json_boolean(r->settled), p);
	if (rc == GB_OK)
		rc = gb_ctl_real_or_null(doc, "", "settle_time", r->settle_time, r->settled, p);
	if (rc == GB_OK && j->strategy == GB_CTL_DELAYED)
		rc = gb_ctl_enc_target(j, &ctl->tg, r, doc, p);
	if (rc == GB_OK && j->strategy == GB_CTL_ADAPTIVE) {
		json_t *o = json_object();
		const char *b = "/parameter";

		rc = gb_enc_set_new(doc, "", "parameter", o, p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(o, b, "name", json_string(
				gb_ctl_adapt_parameter_names[j->adapt_parameter]), p);
		if (rc == GB_OK)
			rc = gb_enc_set_reals(o, b, "mu", r->mu, r->n, p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(o, b, "mu_star", r->mu_star, p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(o, b, "mu_ripple", r->mu_ripple, p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(o, b, "mu_drift", r->mu_drift, p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(o, b, "mu_end", r->mu_end, p);
		if (rc == GB_OK && ctl->has_mu_check)
			rc = gb_ctl_real_or_null(o, b, "fixed_mu_star_distance",
						 ctl->mu_check_distance,
						 isfinite(ctl->mu_check_distance), p);
	}
	if (rc == GB_OK && j->strategy == GB_CTL_BANG) {
		rc = gb_enc_set_reals(doc, "", "switching_fraction", r->switching,
				      (size_t)r->n_periods, p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(doc, "", "e_max_last", r->e_max_last, p);
	}
	return rc;
}

/* The arrays of the scan; row i's run is outs[1 + i]. */
static gb_status gb_ctl_enc_scan(const gb_ctl_job *j, void *const *outs, json_t *doc,
				 gb_ctl_verdict *all, gb_problem *p)
{
	json_t *o = json_object();
	const char *b = "/scan";
	const char *names[] = { "exponent", "exponent_error", "effort_rms", "effort_max",
				"settle_time", "distance", "switching_last", "e_max_last",
				"mu_star", NULL };
	json_t *arr[9], *ctl = json_array(), *set = json_array();
	gb_status rc = gb_enc_set_new(doc, "", "scan", o, p);
	long i, lo = -1, hi = -1, nctl = 0;
	size_t k, len;
	int skipped = 0;

	for (k = 0; names[k] != NULL; k++)
		arr[k] = json_array();
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, b, "parameter",
				    json_string(gb_ctl_scan_names[j->scan_param]), p);
	if (rc == GB_OK)
		rc = gb_enc_set_reals(o, b, "values", j->scan_values, (size_t)j->scan_count, p);
	for (i = 0; rc == GB_OK && i < j->scan_count; i++) {
		const gb_ctl_out *row = outs[1 + i];
		const gb_control_result *r = &row->r;
		gb_ctl_job jv = *j;
		gb_ctl_verdict v;
		double x[9];
		int has[9] = {0};

		*gb_ctl_scan_member(&jv, j->scan_param) = j->scan_values[i];
		memset(&v, 0, sizeof v);
		gb_ctl_judge(&jv, outs[0], row, &row->tg, &v);
		skipped |= !row->ran;
		x[0] = r->exponent, has[0] = row->ran && r->has_exponent;
		x[1] = r->exponent_error, has[1] = has[0];
		x[2] = r->effort_rms_last, has[2] = row->ran;
		x[3] = r->effort_max_last, has[3] = row->ran;
		x[4] = r->settle_time, has[4] = row->ran && r->settled;
		x[5] = v.distance, has[5] = row->ran && isfinite(v.distance);
		x[6] = row->ran && r->switching ? r->switching[r->n_periods - 1] : 0;
		has[6] = row->ran && r->switching != NULL;
		x[7] = r->e_max_last, has[7] = row->ran && j->strategy == GB_CTL_BANG;
		x[8] = r->mu_star, has[8] = row->ran && j->strategy == GB_CTL_ADAPTIVE;
		for (k = 0; names[k] != NULL; k++) {
			if (has[k] && !isfinite(x[k])) {
				gb_problem_set(p, 500, "job-failed", NULL, "", "non-finite value at "
					       "/scan/%s/%ld", names[k], i);
				rc = GB_ENONFINITE;
				break;
			}
			if (json_array_append_new(arr[k], has[k] ? json_real(x[k]) : json_null()))
				rc = GB_ENOMEM;
		}
		if (json_array_append_new(ctl, json_boolean(v.controlled)) ||
		    json_array_append_new(set, json_boolean(row->ran && r->settled)))
			rc = GB_ENOMEM;
		if (rc == GB_ENOMEM)
			gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		if (v.controlled) {
			nctl++;
			if (lo < 0)
				lo = i;
			hi = i;
		}
		if (i == 0)
			*all = v;
	}
	for (k = 0; names[k] != NULL; k++) {
		int keep = rc == GB_OK &&
			   (k != 5 || j->strategy == GB_CTL_DELAYED) &&
			   (k != 6 && k != 7 ? 1 : j->strategy == GB_CTL_BANG) &&
			   (k != 8 || j->strategy == GB_CTL_ADAPTIVE);

		if (keep)
			rc = gb_enc_set_new(o, b, names[k], arr[k], p);
		else
			json_decref(arr[k]);
	}
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, b, "settled", set, p);
	else
		json_decref(set);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, b, "controlled", ctl, p);
	else
		json_decref(ctl);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, b, "skipped", json_boolean(skipped), p);
	if (rc == GB_OK && gb_ctl_neutral(j) && j->exponent)
		rc = gb_enc_set_new(o, b, "exponent_why", json_string(gb_ctl_no_exponent_why), p);
	if (rc != GB_OK)
		return rc;
	/* the scan's judgement: where the control works */
	all->controlled = nctl > 0;
	len = strlen(all->reason);
	if (all->infeasible)
		return GB_OK;   /* the first row's reason says why, nothing was run */
	if (nctl == 0)
		snprintf(all->reason, sizeof all->reason, "controlled at none of the %ld "
			 "values of %s in [%.6g, %.6g]", j->scan_count,
			 gb_ctl_scan_names[j->scan_param], j->scan_from, j->scan_to);
	else
		snprintf(all->reason, sizeof all->reason, "controlled at %ld of the %ld values "
			 "of %s, the first at %.6g and the last at %.6g (per value: "
			 "scan.controlled; each value's checks as in single mode)", nctl,
			 j->scan_count, gb_ctl_scan_names[j->scan_param], j->scan_values[lo],
			 j->scan_values[hi]);
	(void)len;
	return GB_OK;
}

/* The accuracy and cost blocks: runs[0 .. n-1] the runs of ntasks tasks, t0 task 1's
 * output (the path of the scan rows). */
static gb_status gb_ctl_enc_acc(const gb_ctl_job *j, void *const *outs, size_t n,
				size_t ntasks, const gb_ctl_task_out *t1, json_t *doc,
				gb_problem *p)
{
	json_t *acc = json_object(), *cost = json_object(), *th = json_object();
	const char *a = "/accuracy", *c = "/cost";
	unsigned long nfe = 0, steps = 0, sd = 0, ss = 0, ev = 0;
	double wall = 0, ren = 0;
	gb_status rc = gb_enc_set_new(doc, "", "accuracy", acc, p);
	size_t t;

	for (t = 0; t < n; t++) {
		const gb_ctl_out *o = outs[t];

		nfe += o->r.stats.nfe + o->tg.stats.nfe + o->mu_check_nfe;
		steps += o->r.stats.accepted + o->r.stats.rejected + o->tg.stats.accepted +
			 o->tg.stats.rejected;
		sd += o->r.stops_delay;
		ss += o->r.stops_switch;
		ev += o->r.events;
		wall += o->r.wall_s + o->tg.wall_s;
		if (o->ran && o->r.has_exponent)
			ren = o->r.renormalize;
	}
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "cost", cost, p);
	else
		json_decref(cost);
	if (rc == GB_OK)
		rc = gb_integrator_encode(acc, a, &j->integ, p);
	if (rc == GB_OK && j->exponent) {
		rc = gb_enc_set_new(acc, a, "exponent_method",
				    json_string(gb_ctl_exp_method_names[j->exp_method]), p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(acc, a, "renormalize", ren, p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(acc, a, "exponent_periods",
					    json_integer(j->periods - j->transient_periods), p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(acc, a, "error_estimate_kind", json_string(
				"exponent_error: the standard error of 10 block means over the "
				"measured window; exponent_bias: the start-up bias estimate; an "
				"exponent is negative (or positive) when beyond twice the larger of "
				"the two"), p);
	}
	if (rc == GB_OK && t1 != NULL && t1->batched) {
		char b[320];

		snprintf(b, sizeof b, "dop853 (batched tangent, %d lanes %s): the scan's rows in "
			 "groups of %d in lockstep, per-lane step control; the exponent from "
			 "the full tangent frame, the effort in closed form; the uncontrolled "
			 "run scalar", t1->isa == GB_BATCH_AVX512 ? 8 : 4,
			 gb_batch_isa_str(t1->isa), GB_CTL_GROUP);
		rc = gb_enc_set_new(acc, a, "batched", json_string(b), p);
	}
	if (rc == GB_OK && j->strategy == GB_CTL_DELAYED)
		rc = gb_enc_set_new(acc, a, "target", json_pack("{s:s,s:f,s:f}", "method",
				    "shooting: Newton on the q-th stroboscopic map of the "
				    "uncontrolled system (minimal period q), dop853",
				    "rtol", GB_CTL_TARGET_RTOL, "tol", j->target_tol), p);
	if (rc == GB_OK) {
		rc = gb_enc_set_new(acc, a, "thresholds", th, p);
		th = NULL;
	}
	if (rc == GB_OK) {
		json_t *h = json_object_get(acc, "thresholds");
		const char *b = "/accuracy/thresholds";

		rc = gb_enc_set_real(h, b, "effort_fall", GB_CTL_EFFORT_FALL, p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(h, b, "on_target", GB_CTL_ON_TARGET, p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(h, b, "settle", 1e-6, p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(h, b, "mu_drift", GB_CTL_MU_DRIFT, p);
	}
	json_decref(th);
	if (rc == GB_OK)
		rc = gb_enc_set_real(cost, c, "wall_s", wall, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(cost, c, "rhs_evals", json_integer((json_int_t)nfe), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(cost, c, "steps", json_integer((json_int_t)steps), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(cost, c, "tasks", json_integer((json_int_t)ntasks), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(cost, c, "stops_delay", json_integer((json_int_t)sd), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(cost, c, "stops_switch", json_integer((json_int_t)ss), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(cost, c, "events", json_integer((json_int_t)ev), p);
	return rc;
}

/* The runs of the tasks' outputs in run order into runs[0 .. nruns-1]; -1 when one is
 * missing or twice. */
static int gb_ctl_flatten(void *const *outs, size_t n, void **runs, size_t nruns)
{
	size_t t, k;

	for (t = 0; t < n; t++) {
		const gb_ctl_task_out *o = outs[t];

		for (k = 0; k < o->count; k++) {
			if (o->first + k >= nruns || runs[o->first + k] != NULL)
				return -1;
			runs[o->first + k] = &o->row[k];
		}
	}
	for (k = 0; k < nruns; k++)
		if (runs[k] == NULL)
			return -1;
	return 0;
}

static gb_status gb_ctl_reduce(const void *spec, void *const *tasks, size_t ntasks,
			       char **result, size_t *len, gb_problem *p)
{
	const gb_ctl_job *j = spec;
	size_t n = 1 + (j->has_scan ? (size_t)j->scan_count : 1);
	void **outs = calloc(n, sizeof *outs);
	const gb_ctl_out *unc;
	double T = gb_model_period(&j->model);
	json_t *doc = json_object();
	gb_ctl_verdict v;
	gb_status rc;

	memset(&v, 0, sizeof v);
	v.checks = json_array();
	if (doc == NULL || v.checks == NULL || outs == NULL) {
		json_decref(doc);
		json_decref(v.checks);
		free(outs);
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		return GB_ENOMEM;
	}
	if (gb_ctl_flatten(tasks, ntasks, outs, n) != 0) {
		json_decref(doc);
		json_decref(v.checks);
		free(outs);
		gb_problem_set(p, 500, "job-failed", NULL, "", "the control tasks' runs do not "
			       "cover the job");
		return GB_EINVAL;
	}
	unc = outs[0];
	rc = gb_enc_set_new(doc, "", "kind", json_string("control"), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "mode", json_string(j->has_scan ? "scan" : "single"), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "strategy",
				    json_string(gb_ctl_strategy_names[j->strategy]), p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(doc, "", "period", T, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(doc, "", "t_on", (double)j->t_on_periods * T, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(doc, "", "t_end", (double)(j->t_on_periods + j->periods) * T, p);
	if (rc == GB_OK && !j->has_scan) {
		gb_ctl_judge(j, unc, outs[1], &((const gb_ctl_out *)outs[1])->tg, &v);
		rc = gb_ctl_enc_single(j, unc, outs[1], doc, p);
	} else if (rc == GB_OK) {
		json_t *uo = json_object();
		const gb_control_result *r = &unc->r;

		rc = gb_enc_set_new(doc, "", "uncontrolled", uo, p);
		if (rc == GB_OK)
			rc = gb_ctl_real_or_null(uo, "/uncontrolled", "exponent", r->exponent,
						 r->has_exponent, p);
		if (rc == GB_OK)
			rc = gb_ctl_real_or_null(uo, "/uncontrolled", "exponent_error",
						 r->exponent_error, r->has_exponent, p);
		if (rc == GB_OK)
			rc = gb_ctl_rows(uo, "/uncontrolled", "section", r->section_x +
					 3 * (r->n_section - (size_t)j->section_points),
					 (size_t)j->section_points, p);
		json_decref(v.checks);
		v.checks = NULL;
		if (rc == GB_OK)
			rc = gb_ctl_enc_scan(j, outs, doc, &v, p);
		if (rc == GB_OK && j->strategy == GB_CTL_DELAYED)
			rc = gb_ctl_enc_target(j, &unc->tg, NULL, doc, p);
	}
	if (rc == GB_OK)
		rc = gb_ctl_enc_judgement(&v, doc, p);
	if (rc == GB_OK)
		rc = gb_ctl_enc_acc(j, outs, n, ntasks, ntasks > 1 ? tasks[1] : NULL, doc, p);
	if (rc == GB_OK)
		rc = gb_enc_dump(doc, result, len, p);
	json_decref(v.checks);
	json_decref(doc);
	free(outs);
	return rc;
}

/* ---- task outputs as bytes (wire.c) ----------------------------------------------------- */

/* The arrays of a run (in this order), with their lengths; mu and switching may be absent. */
#define GB_CTL_NARR 9

static void gb_ctl_arrays(gb_control_result *r, double ***a, size_t *len)
{
	a[0] = &r->section_t, len[0] = r->n_section;
	a[1] = &r->section_x, len[1] = 3 * r->n_section;
	a[2] = &r->t, len[2] = r->n;
	a[3] = &r->x, len[3] = 3 * r->n;
	a[4] = &r->u, len[4] = r->n;
	a[5] = &r->mu, len[5] = r->n;
	a[6] = &r->effort_rms, len[6] = (size_t)r->n_periods;
	a[7] = &r->effort_max, len[7] = (size_t)r->n_periods;
	a[8] = &r->switching, len[8] = (size_t)r->n_periods;
}

/*
 * The output as bytes: the gb_ctl_task_out, then per run its gb_ctl_out and a word of
 * which arrays follow (bit k: array k of gb_ctl_arrays), then those arrays.
 */
static gb_status gb_ctl_encode(const void *spec, const void *out, gb_wire *w)
{
	const gb_ctl_task_out *t = out;
	size_t k;

	(void)spec;
	gb_wire_put(w, t, sizeof *t);
	for (k = 0; k < t->count; k++) {
		gb_ctl_out o = t->row[k];
		double **a[GB_CTL_NARR];
		size_t len[GB_CTL_NARR], m;
		uint32_t has = 0;

		gb_ctl_arrays(&o.r, a, len);
		for (m = 0; m < GB_CTL_NARR; m++)
			if (*a[m] != NULL && len[m] > 0)
				has |= (uint32_t)1 << m;
		gb_wire_put(w, &o, sizeof o);
		gb_wire_put(w, &has, sizeof has);
		for (m = 0; m < GB_CTL_NARR; m++)
			if (has >> m & 1)
				gb_wire_put(w, *a[m], len[m] * sizeof(double));
	}
	return w->failed ? GB_ENOMEM : GB_OK;
}

/* Run i from r into o (its counts checked against the spec); GB_EINVAL, GB_ENOMEM. */
static gb_status gb_ctl_decode_run(const gb_ctl_job *j, size_t i, gb_wire_rd *r,
				   gb_ctl_out *o)
{
	int controlled = i > 0;

	double **a[GB_CTL_NARR];
	size_t len[GB_CTL_NARR], m;
	uint32_t has;

	if (gb_wire_get(r, o, sizeof *o) || gb_wire_get(r, &has, sizeof has)) {
		memset(o, 0, sizeof *o);
		return GB_EINVAL;
	}
	gb_ctl_arrays(&o->r, a, len);
	for (m = 0; m < GB_CTL_NARR; m++)
		*a[m] = NULL;
	if (o->r.n_section > (size_t)(j->t_on_periods + j->periods) + 1 ||
	    o->r.n > (size_t)j->max_points || o->r.n_periods < 0 || o->r.n_periods > j->periods ||
	    has >> GB_CTL_NARR != 0)
		return GB_EINVAL;
	for (m = 0; m < GB_CTL_NARR; m++) {
		if (!(has >> m & 1))
			continue;
		if (len[m] == 0 || !gb_wire_has(r, len[m], sizeof(double)))
			return GB_EINVAL;
		*a[m] = malloc(len[m] * sizeof(double));
		if (*a[m] == NULL)
			return GB_ENOMEM;
		gb_wire_get(r, *a[m], len[m] * sizeof(double));
	}
	/* what the encoders read must be there */
	if ((o->r.n_section > 0 && (o->r.section_t == NULL || o->r.section_x == NULL)) ||
	    (o->r.n > 0 && (o->r.t == NULL || o->r.x == NULL || o->r.u == NULL)) ||
	    (o->r.n_periods > 0 && (o->r.effort_rms == NULL || o->r.effort_max == NULL)) ||
	    (controlled && j->strategy == GB_CTL_BANG && o->ran && o->r.switching == NULL) ||
	    (controlled && j->strategy == GB_CTL_ADAPTIVE && o->r.n > 0 && o->r.mu == NULL))
		return GB_EINVAL;
	return GB_OK;
}

static gb_status gb_ctl_decode(const void *spec, size_t i, gb_wire_rd *r, void **out)
{
	const gb_ctl_job *j = spec;
	gb_ctl_task_out *t = calloc(1, sizeof *t);
	size_t first, count, k;
	gb_status rc = GB_OK;

	*out = NULL;
	if (t == NULL)
		return GB_ENOMEM;
	gb_ctl_task_runs(j, i, &first, &count);
	if (gb_wire_get(r, t, sizeof *t) || t->first != first || t->count != count) {
		free(t);
		return GB_EINVAL;
	}
	t->row = calloc(count, sizeof *t->row);
	if (t->row == NULL) {
		free(t);
		return GB_ENOMEM;
	}
	for (k = 0; k < count && rc == GB_OK; k++)
		rc = gb_ctl_decode_run(j, first + k, r, &t->row[k]);
	if (rc != GB_OK) {
		gb_ctl_task_free(t);
		return rc;
	}
	*out = t;
	return GB_OK;
}

static void gb_ctl_clear(void *spec)
{
	(void)spec;
}

const gb_kind gb_kind_control = {
	.name = "control",
	.spec_size = sizeof(gb_ctl_job),
	.parse = gb_ctl_parse,
	.doc = "Chaos control (the paper's sections 8-13): the uncontrolled and the "
	       "controlled run side by side under one strategy (constant or periodic torque, "
	       "dither, delayed feedback, adaptive, bang-bang) with the largest exponents, "
	       "the control effort, the orbit reached and a judgement; or, in scan mode, "
	       "the exponent and the effort against one strategy parameter (Figs 18, 19).",
	.fields = gb_control_rows,
	.clear = gb_ctl_clear,
	.ntasks = gb_ctl_ntasks,
	.run_task = gb_ctl_task,
	.free_task = gb_ctl_task_free,
	.reduce = gb_ctl_reduce,
	.task_size = sizeof(gb_ctl_task_out),
	.encode_task = gb_ctl_encode,
	.decode_task = gb_ctl_decode,
};
