/*
 * stability.c: the stability job: its fields, tasks and result.
 *
 * Its fields: gb_stability_rows below (`gimbal fields stability`). The work is
 * bounded at submission: every Floquet computation of the job needs rho T <= 700
 * (core/stability.h) and a chart at most GB_STAB_CHART_WORK_MAX summed rho T.
 *
 * Tasks: task 0 the two equilibria at the spec's parameters (eigenvalues, Lyapunov
 * checks, Floquet multipliers at rtol and at a companion 100 rtol), task 1 + i the
 * chart's row i (gamma_i, every eta). The result, in this key order:
 *
 *   {"kind","equilibria":[{"name","state","jacobian","eigenvalues","verdict",
 *     "verdict_test","lyapunov_function":{..},"floquet_multipliers","forced_verdict",
 *     "forced_verdict_test","floquet":{..}} x 2], "chart":{..}?, "accuracy", "cost"}
 *
 * Only cost.wall_s differs between two runs of the same job.
 */
#include "api/desc.h"

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/model.h"
#include "core/ode.h"
#include "core/stability.h"

#define GB_STAB_RTOL_MIN 1e-14
#define GB_STAB_RTOL_MAX 1e-6
#define GB_STAB_RTOL_DEFAULT 1e-12
#define GB_STAB_COMPANION 100.0         /* companion run at 100 rtol: the error estimate */
#define GB_STAB_CHART_COUNT_MAX 201
/* Summed rho T of a chart's Floquet runs: at about 3 us per unit (dop853, rtol 1e-12,
 * measured) some 90 s of one core, spread over the workers by rows. */
#define GB_STAB_CHART_WORK_MAX 3e7

typedef struct gb_stab_axis {
	double from, to;   /* first and last value, from <= to (equal when count = 1) */
	size_t count;      /* number of values, 1..GB_STAB_CHART_COUNT_MAX */
} gb_stab_axis;

typedef struct gb_stab_job {
	gb_model model;                 /* the spec's parameters, checked */
	gb_torque torque;               /* model.torque (GB_TORQUE_NONE: none) */
	double mt;                      /* the constant torque it amounts to, holding the
					 * equilibria (0: none; gb_stab_check_model) */
	const gb_stepper_type *method;  /* dop853 or dopri5 */
	int method_ix;                  /* its index in gb_stab_methods */
	double rtol;                    /* atol = rtol */
	int has_chart;                  /* 1 when the spec has a chart */
	gb_stab_axis gamma, eta;        /* the chart's axes (has_chart) */
} gb_stab_job;

static const char *const gb_stab_eq_names[GB_MODEL_NEQUILIBRIA] = { "inverted", "hanging" };
static const char *const gb_stab_methods[] = { "dop853", "dopri5", NULL };

/* ---- spec ----------------------------------------------------------------------- */

/* A model check failure as 422 invalid-physics at ptr (or at the field core names). */
static int gb_stab_physics(const gb_model *m, const char *ptr, gb_problem *p)
{
	gb_error err = { 0 };
	char own[sizeof err.field + 1];

	if (gb_model_check(m, &err) == GB_OK)
		return 0;
	snprintf(own, sizeof own, "/%s", err.field[0] ? err.field : "model");
	return gb_problem_set(p, 422, "invalid-physics", NULL, ptr ? ptr : own, "%s", err.msg);
}

/*
 * model.torque: the equilibria it leaves (core/stability.h). A constant torque m, or a
 * periodic one with omega = 0 (m = amplitude sin(phase)), or any with amplitude 0, is the
 * constant mt; with gamma = 0 and |mt| <= 1 the equilibria are (0, asin mt, 0) and
 * (0, pi - asin mt, 0), the system's after t_on (an equilibrium does not depend on when
 * the torque came on). A time-varying torque, or one with the support vibrating, leaves
 * none: 422 with the reason (its periodic orbits are the ihb kind's).
 */
static int gb_stab_check_torque(gb_fctx *c, gb_problem *p)
{
	gb_stab_job *sj = c->spec;
	const gb_torque *q = &sj->torque;
	gb_error err = { 0 };
	char ptr[sizeof err.field + 8];

	sj->mt = 0;
	if (q->kind == GB_TORQUE_NONE || q->amplitude == 0)
		return 0;
	if (q->kind == GB_TORQUE_CONSTANT)
		sj->mt = q->amplitude;
	else if (q->kind == GB_TORQUE_PERIODIC && q->omega == 0)
		sj->mt = q->amplitude * sin(q->phase);
	else
		return gb_problem_set(p, 422, "invalid-combination", NULL, "/model/torque",
				      "a %s torque leaves no equilibrium: x1 = x3 = 0 needs "
				      "(1 + gamma sin(eta tau)) sin beta = m(tau) at every tau, which "
				      "no constant beta meets for a time-varying m; the torqued "
				      "system's periodic orbits (and their Floquet multipliers) are "
				      "the ihb kind's", q->kind == GB_TORQUE_PERIODIC ? "periodic"
				      : "square-wave");
	if (gb_stability_torque_check(c->model, sj->mt, &err) != GB_OK) {
		snprintf(ptr, sizeof ptr, "/model/%s", err.field[0] ? err.field : "torque");
		if (strcmp(ptr, "/model/torque/value") == 0 && q->kind != GB_TORQUE_CONSTANT)
			snprintf(ptr, sizeof ptr, "/model/torque/amplitude");
		return gb_problem_set(p, 422, strcmp(err.field, "torque") == 0
				      ? "invalid-combination" : "out-of-range", NULL, ptr, "%s",
				      err.msg);
	}
	return 0;
}

/* The forced linearisation's growth over one period is bounded (core/stability.h). */
static int gb_stab_check_model(gb_fctx *c, const gb_fdesc *f, const char *ptr, gb_problem *p)
{
	const gb_stab_job *sj = c->spec;
	double growth;

	if (gb_stab_check_torque(c, p))
		return -1;
	growth = gb_stability_growth(c->model, sj->mt);

	if (!(growth <= GB_STABILITY_GROWTH_MAX))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/model",
				      "the forced linearisation may grow by e^%.4g over one period "
				      "(rho T with rho = max ||J(tau)||, T = 2 pi / eta = %.6g), more "
				      "than e^%g: raise eta or lower |gamma|", growth,
				      gb_model_period(c->model), GB_STABILITY_GROWTH_MAX);
	return 0;
}

static int gb_stab_check_method(gb_fctx *c, const gb_fdesc *f, const char *ptr, gb_problem *p)
{
	gb_stab_job *sj = c->spec;

	sj->method = gb_stepper_find(gb_stab_methods[sj->method_ix]);
	return 0;
}

/* An axis (gamma or eta, f->off its gb_stab_axis): each end a valid body, from <= to,
 * count 1 only for a single value. */
static int gb_stab_check_axis(gb_fctx *c, const gb_fdesc *f, const char *base, gb_problem *p)
{
	gb_stab_axis *ax = GB_FD_AT(c->spec, f->off, gb_stab_axis);
	char ptr[64];
	int end;

	for (end = 0; end < 2; end++) {
		gb_model me = *c->model;
		double *v = strcmp(f->name, "gamma") == 0 ? &me.gamma : &me.eta;

		*v = end ? ax->to : ax->from;
		gb_pointer_join(ptr, sizeof ptr, base, end ? "to" : "from");
		if (gb_stab_physics(&me, ptr, p))
			return -1;
	}
	gb_pointer_join(ptr, sizeof ptr, base, "to");
	if (!(ax->to >= ax->from))
		return gb_problem_set(p, 422, "out-of-range", NULL, ptr,
				      "to = %.17g must be >= from = %.17g", ax->to, ax->from);
	gb_pointer_join(ptr, sizeof ptr, base, "count");
	if (ax->count == 1 && ax->to != ax->from)
		return gb_problem_set(p, 422, "out-of-range", NULL, ptr,
				      "count = 1 needs from = to (a single value)");
	return 0;
}

/* Value i of an axis; the last one is exactly to. */
static double gb_stab_axis_value(const gb_stab_axis *ax, size_t i)
{
	if (ax->count == 1 || i + 1 == ax->count)
		return ax->to;
	return ax->from + (ax->to - ax->from) * (double)i / (double)(ax->count - 1);
}

/* The model of chart point (row i, column j). */
static gb_model gb_stab_chart_model(const gb_stab_job *sj, size_t i, size_t j)
{
	gb_model m = sj->model;

	m.gamma = gb_stab_axis_value(&sj->gamma, i);
	m.eta = gb_stab_axis_value(&sj->eta, j);
	return m;
}

/* The chart's work: rho T at every point <= the core's limit, summed <= the job's. */
static int gb_stab_chart_work(gb_fctx *c, const gb_fdesc *f, const char *ptr, gb_problem *p)
{
	const gb_stab_job *sj = c->spec;
	gb_model worst = sj->model;
	double g, sum = 0;
	size_t i, j;

	/* rho grows with |gamma| and T = 2 pi / eta falls with eta: the worst corner */
	worst.gamma = fmax(fabs(sj->gamma.from), fabs(sj->gamma.to));
	worst.eta = sj->eta.from;
	if (!sj->has_chart)
		return 0;
	if (sj->mt != 0)
		return gb_problem_set(p, 422, "invalid-combination", NULL, "/chart",
				      "a chart varies gamma, and with the torque m = %.10g the "
				      "equilibria exist only at gamma = 0: drop the chart or the "
				      "torque", sj->mt);
	g = gb_stability_growth(&worst, 0);
	if (!(g <= GB_STABILITY_GROWTH_MAX))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/chart/eta/from",
				      "at |gamma| = %.6g and eta = %.6g the forced linearisation "
				      "may grow by e^%.4g over one period (rho T), more than e^%g: "
				      "raise eta.from or lower |gamma|", worst.gamma, worst.eta, g,
				      GB_STABILITY_GROWTH_MAX);
	for (i = 0; i < sj->gamma.count; i++)
		for (j = 0; j < sj->eta.count; j++) {
			gb_model m = gb_stab_chart_model(sj, i, j);

			sum += GB_MODEL_NEQUILIBRIA * gb_stability_growth(&m, 0);
		}
	if (!(sum <= GB_STAB_CHART_WORK_MAX))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/chart",
				      "the chart's Floquet runs sum to rho T = %.4g, more than "
				      "%g (about 90 s of one core): fewer points or larger eta",
				      sum, GB_STAB_CHART_WORK_MAX);
	return 0;
}

#define STAB(m) offsetof(gb_stab_job, m)
#define AXIS(ax, what) \
	{ .name = "from", .type = GB_F_NUMBER, .off = STAB(ax.from), .flags = GB_FD_REQUIRED, \
	  .doc = "First " what "." }, \
	{ .name = "to", .type = GB_F_NUMBER, .off = STAB(ax.to), .flags = GB_FD_REQUIRED, \
	  .doc = "Last " what ", >= from." }, \
	{ .name = "count", .type = GB_F_INTEGER, .off = STAB(ax.count), \
	  .flags = GB_FD_REQUIRED | GB_FD_AS_SIZE | GB_FD_MIN | GB_FD_MAX, .lo = 1, \
	  .hi = GB_STAB_CHART_COUNT_MAX, .doc = "Evenly spaced values (1: from = to)." }, \
	{ .name = NULL }

static const gb_fdesc gb_stab_gamma_rows[] = { AXIS(gamma, "gamma") };
static const gb_fdesc gb_stab_eta_rows[] = { AXIS(eta, "eta") };

static const gb_fdesc gb_stab_chart_rows[] = {
	{ .name = "gamma", .type = GB_F_OBJECT, .off = STAB(gamma), .sub = gb_stab_gamma_rows,
	  .flags = GB_FD_REQUIRED | GB_FD_ABSENT_EMPTY, .check = gb_stab_check_axis,
	  .doc = "The rows: values of the vibration amplitude." },
	{ .name = "eta", .type = GB_F_OBJECT, .off = STAB(eta), .sub = gb_stab_eta_rows,
	  .flags = GB_FD_REQUIRED | GB_FD_ABSENT_EMPTY, .check = gb_stab_check_axis,
	  .doc = "The columns: values of the forcing frequency." },
	{ .name = NULL }
};

static const gb_fdesc gb_stab_integrator_rows[] = {
	{ .name = "method", .type = GB_F_ENUM, .off = STAB(method_ix), .names = gb_stab_methods,
	  .dflt = 0, .check = gb_stab_check_method, .doc = "The monodromy matrix needs an "
	  "adaptive method with a tight tolerance: dop853 or dopri5." },
	{ .name = "rtol", .type = GB_F_NUMBER, .off = STAB(rtol), .flags = GB_FD_MIN | GB_FD_MAX,
	  .lo = GB_STAB_RTOL_MIN, .hi = GB_STAB_RTOL_MAX, .dflt = GB_STAB_RTOL_DEFAULT,
	  .doc = "Relative tolerance of the fundamental matrix; atol = rtol (each piece starts "
	  "at the identity)." },
	{ .name = NULL }
};

static const gb_model_arg gb_stab_model_arg = { STAB(torque) };

const gb_fdesc gb_stability_rows[] = {
	{ .name = "kind", .type = GB_F_KIND },
	{ .name = "model", .type = GB_F_CUSTOM, .off = STAB(model), .custom = &gb_fc_model,
	  .arg = &gb_stab_model_arg, .check = gb_stab_check_model, .doc = "The parameters. "
	  "A constant torque m (gamma = 0, |m| <= 1) holds the equilibria at beta = asin m "
	  "and pi - asin m; a time-varying torque or one with gamma != 0 leaves none (422: "
	  "the torqued orbits are the ihb kind's)." },
	{ .name = "integrator", .type = GB_F_OBJECT, .sub = gb_stab_integrator_rows,
	  .flags = GB_FD_ABSENT_EMPTY, .doc = "The method of the Floquet multipliers.",
	  .form = "{\"label\":\"Integrator\"}" },
	{ .name = "chart", .type = GB_F_OBJECT, .sub = gb_stab_chart_rows,
	  .given_off = STAB(has_chart), .check = gb_stab_chart_work, .doc = "Optional: the "
	  "forced verdicts of both equilibria over a gamma x eta grid (rows are tasks).",
	  .form = "{\"label\":\"Chart over gamma x eta\",\"toggle\":true}" },
	{ .name = NULL }
};

static int gb_stab_parse(const json_t *root, void *spec, gb_problem *p)
{
	gb_fctx c = { .root = root, .spec = spec };

	return gb_desc_parse(gb_stability_rows, root, "", &c, p);
}

/* ---- tasks ---------------------------------------------------------------------- */

/* One equilibrium at the spec's parameters. */
typedef struct gb_stab_eq {
	gb_stability_eigen eig;    /* unforced linearisation */
	gb_lyapunov_check lyap;    /* the paper's V */
	gb_floquet flo;            /* multipliers at rtol */
	gb_floquet companion;      /* the same at GB_STAB_COMPANION rtol */
} gb_stab_eq;

/* A task's partial result: task 0 fills eq, a chart row the arrays. */
typedef struct gb_stab_task {
	gb_stab_eq eq[GB_MODEL_NEQUILIBRIA];  /* task 0 */
	size_t n;                  /* chart row: number of eta values */
	int *verdict;              /* chart row: [e * n + j] gb_verdict of equilibrium e */
	double *modulus;           /* chart row: [e * n + j] largest |mu| */
	double wall_s;             /* this task's wall time */
	unsigned long nfe;         /* its RHS evaluations */
	unsigned long steps;       /* its steps */
} gb_stab_task;

static void gb_stab_task_free(void *out)
{
	gb_stab_task *t = out;

	if (t == NULL)
		return;
	free(t->verdict);
	free(t->modulus);
	free(t);
}

static size_t gb_stab_ntasks(const void *spec)
{
	const gb_stab_job *sj = spec;

	return 1 + (sj->has_chart ? sj->gamma.count : 0);
}

static double gb_stab_now(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Progress of run k of n inside a task, mapped into the task's [0, 1]. */
typedef struct gb_stab_prog {
	gb_progress_fn fn;   /* the caller's, may be NULL */
	void *ctx;
	double lo, span;     /* this run's share */
} gb_stab_prog;

static int gb_stab_progress(double f, void *ctx)
{
	const gb_stab_prog *pg = ctx;

	return pg->fn != NULL ? pg->fn(pg->lo + pg->span * f, pg->ctx) : 0;
}

static gb_status gb_stab_floquet_run(const gb_model *m, double mt, int e,
				     const gb_floquet_opts *o, gb_stab_prog *pg, gb_floquet *f,
				     gb_stab_task *t, gb_problem *p)
{
	gb_error err = { 0 };
	gb_status rc = gb_stability_floquet(m, mt, e, o, gb_stab_progress, pg, f, &err);

	if (rc != GB_OK)
		return gb_core_failed(rc, &err, p);
	t->nfe += f->nfe;
	t->steps += f->steps;
	return GB_OK;
}

/* Task 0: both equilibria at the spec's parameters. */
static gb_status gb_stab_task_equilibria(const gb_stab_job *sj, gb_progress_fn progress,
					 void *ctx, gb_stab_task *t, gb_problem *p)
{
	gb_floquet_opts o = { sj->method, sj->rtol };
	gb_floquet_opts oc = { sj->method, fmin(GB_STAB_COMPANION * sj->rtol, 1e-4) };
	gb_stab_prog pg = { progress, ctx, 0, 0.25 };
	gb_error err = { 0 };
	gb_status rc = GB_OK;
	int e;

	for (e = 0; e < GB_MODEL_NEQUILIBRIA && rc == GB_OK; e++) {
		gb_stab_eq *q = &t->eq[e];

		rc = gb_stability_eigen_run(&sj->model, sj->mt, e, &q->eig, &err);
		if (rc == GB_OK)
			rc = gb_stability_lyapunov(&sj->model, sj->mt, e, &q->lyap, &err);
		if (rc != GB_OK)
			return gb_core_failed(rc, &err, p);
		pg.lo = 0.5 * e;
		rc = gb_stab_floquet_run(&sj->model, sj->mt, e, &o, &pg, &q->flo, t, p);
		pg.lo += 0.25;
		if (rc == GB_OK)
			rc = gb_stab_floquet_run(&sj->model, sj->mt, e, &oc, &pg, &q->companion,
						 t, p);
	}
	return rc;
}

/* Task 1 + i: chart row i (gamma_i, every eta_j). */
static gb_status gb_stab_task_row(const gb_stab_job *sj, size_t i, gb_progress_fn progress,
				  void *ctx, gb_stab_task *t, gb_problem *p)
{
	gb_floquet_opts o = { sj->method, sj->rtol };
	gb_stab_prog pg = { NULL, NULL, 0, 0 };
	size_t j, n = sj->eta.count;
	gb_status rc = GB_OK;
	int e;

	t->n = n;
	t->verdict = calloc(GB_MODEL_NEQUILIBRIA * n, sizeof *t->verdict);
	t->modulus = calloc(GB_MODEL_NEQUILIBRIA * n, sizeof *t->modulus);
	if (t->verdict == NULL || t->modulus == NULL) {
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		return GB_ENOMEM;
	}
	for (j = 0; j < n && rc == GB_OK; j++) {
		gb_model m = gb_stab_chart_model(sj, i, j);

		for (e = 0; e < GB_MODEL_NEQUILIBRIA && rc == GB_OK; e++) {
			gb_floquet f;

			rc = gb_stab_floquet_run(&m, 0, e, &o, &pg, &f, t, p);
			t->verdict[(size_t)e * n + j] = (int)f.verdict;
			t->modulus[(size_t)e * n + j] = f.modulus_max;
		}
		if (rc == GB_OK && progress != NULL && progress((double)(j + 1) / (double)n, ctx)) {
			gb_problem_set(p, 409, "cancelled", NULL, "", "the job was cancelled");
			rc = GB_ECANCELED;
		}
	}
	return rc;
}

/* Chart row i (task 1 + i) as a partial result (gb_report_item): its index, gamma, and
 * per equilibrium the verdicts and largest moduli over eta, as the result's chart. */
static void gb_stab_report(const gb_stab_job *sj, size_t i, const gb_stab_task *t,
			   gb_progress_fn progress, void *ctx)
{
	json_t *item = json_pack("{s:I,s:f,s:[],s:[]}", "index", (json_int_t)i, "value",
				 gb_stab_axis_value(&sj->gamma, i), "verdict", "modulus_max");
	size_t j;
	int e;

	for (e = 0; item != NULL && e < GB_MODEL_NEQUILIBRIA; e++) {
		json_t *v = json_array(), *m = json_array();

		for (j = 0; v != NULL && m != NULL && j < t->n; j++)
			if (json_array_append_new(v, json_integer(t->verdict[(size_t)e * t->n + j])) ||
			    json_array_append_new(m, json_real(t->modulus[(size_t)e * t->n + j])))
				break;
		if (v == NULL || m == NULL || j < t->n ||
		    json_array_append(json_object_get(item, "verdict"), v) ||
		    json_array_append(json_object_get(item, "modulus_max"), m)) {
			json_decref(item);
			item = NULL;
		}
		json_decref(v);
		json_decref(m);
	}
	gb_report_item(progress, ctx, item);
	json_decref(item);
}

/* gb_kind.report_task: a finished chart row (task 1 + i), as the task reports it. */
static void gb_stab_report_task(const void *spec, size_t i, const void *out,
				gb_progress_fn progress, void *ctx)
{
	if (i > 0)
		gb_stab_report(spec, i - 1, out, progress, ctx);
}

static gb_status gb_stab_run_task(const void *spec, size_t i, gb_progress_fn progress, void *ctx,
			      void **out, gb_problem *p)
{
	const gb_stab_job *sj = spec;
	gb_stab_task *t = calloc(1, sizeof *t);
	double t0 = gb_stab_now();
	gb_status rc;

	*out = NULL;
	if (t == NULL) {
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		return GB_ENOMEM;
	}
	if (i == 0)
		gb_report_stage(progress, ctx, "equilibria", NULL, 0);
	else
		gb_report_stage(progress, ctx, "chart", "gamma",
				gb_stab_axis_value(&sj->gamma, i - 1));
	rc = i == 0 ? gb_stab_task_equilibria(sj, progress, ctx, t, p)
	     : gb_stab_task_row(sj, i - 1, progress, ctx, t, p);
	if (rc != GB_OK) {
		gb_stab_task_free(t);
		return rc;
	}
	if (i > 0)
		gb_stab_report(sj, i - 1, t, progress, ctx);
	t->wall_s = gb_stab_now() - t0;
	*out = t;
	return GB_OK;
}

/* ---- result --------------------------------------------------------------------- */

/* 500 job-failed for an allocation failure while encoding; returns GB_ENOMEM. */
static gb_status gb_stab_nomem(gb_problem *p)
{
	gb_problem_set(p, 500, "job-failed", NULL, "", "out of memory while encoding");
	return GB_ENOMEM;
}

/* A JSON array of n complex numbers as [re, im] pairs. */
static gb_status gb_stab_enc_complex(const double (*z)[2], size_t n, const char *base,
				     json_t **out, gb_problem *p)
{
	json_t *a = json_array();
	gb_status rc = a != NULL ? GB_OK : GB_ENOMEM;
	char ptr[128];
	size_t i;

	for (i = 0; i < n && rc == GB_OK; i++) {
		json_t *pair = NULL;

		gb_pointer_index(ptr, sizeof ptr, base, i);
		rc = gb_enc_reals(z[i], 2, ptr, &pair, p);
		if (rc == GB_OK && json_array_append_new(a, pair) != 0)
			rc = GB_ENOMEM;
	}
	if (rc == GB_ENOMEM)
		gb_stab_nomem(p);
	if (rc != GB_OK) {
		json_decref(a);
		a = NULL;
	}
	*out = a;
	return rc;
}

/* obj[key] = the 3x3 matrix s (row-major) as rows. */
static gb_status gb_stab_enc_matrix(json_t *obj, const char *base, const char *key,
				    const double s[9], gb_problem *p)
{
	json_t *a = NULL;
	char ptr[128];
	gb_status rc;

	gb_pointer_join(ptr, sizeof ptr, base, key);
	rc = gb_enc_rows3(s, 3, ptr, &a, p);
	return rc == GB_OK ? gb_enc_set_new(obj, base, key, a, p) : rc;
}

static gb_status gb_stab_enc_text(json_t *obj, const char *base, const char *key,
				  const char *text, gb_problem *p)
{
	return gb_enc_set_new(obj, base, key, json_string(text), p);
}

static const char *gb_stab_sign_name(int sign)
{
	return sign < 0 ? "negative semidefinite" : sign > 0 ? "positive semidefinite"
	       : "indefinite";
}

/* The one-sentence argument of the Lyapunov check, from its numbers. */
static void gb_stab_argument(const gb_lyapunov_check *c, int e, char *buf, size_t size)
{
	const char *vs = c->positive_definite ? "positive definite (Sylvester: all three "
			 "leading minors > 0)" : c->V_eig[2] > 0 && c->V_eig[0] < 0
			 ? "indefinite, positive along y2" : "not definite";

	if (c->verdict == GB_LYAP_INCONCLUSIVE) {
		snprintf(buf, size, "V is %s and Vdot along the unforced linearisation is %s, "
			 "but no derivative of V up to order %d is definite of odd order on "
			 "{Vdot = 0} (dimension %zu): the argument decides nothing here; the "
			 "eigenvalues do.", vs, gb_stab_sign_name(c->Vdot_sign), GB_STABILITY_KMAX,
			 c->null_dim);
		return;
	}
	if (c->order == 1) {
		snprintf(buf, size, "V is %s and Vdot is definite (%s), so by Lyapunov's "
			 "theorem the unforced equilibrium is %s.", vs,
			 gb_stab_sign_name(c->Vdot_sign),
			 gb_lyapunov_verdict_name(c->verdict));
		return;
	}
	snprintf(buf, size, "V is %s; Vdot along the unforced linearisation is %s (the "
		 "paper's Vdot = %s %s, residual %.2g) and vanishes on a set of dimension %zu, "
		 "on which the first non-zero derivative of V is of order %d (on y1 = y3 = 0: "
		 "V''' = %.6g y2^2, the paper's formula %.6g%s), so by %s the unforced "
		 "equilibrium is %s; this says nothing about gamma != 0, where Vdot gains a term "
		 "that changes sign with sin(eta tau): the Floquet multipliers decide that.", vs,
		 gb_stab_sign_name(c->Vdot_sign), e == 1 ? "-k1 y1^2 - k2 y3^2"
		 : "k1 x1^2 + k2 x3^2", c->paper_holds ? "holds" : "does NOT hold",
		 c->paper_residual, c->null_dim, c->order, c->V3_y2, c->paper_V3_y2,
		 e == 1 ? ", which it prints as a second derivative" : "",
		 c->verdict == GB_LYAP_ASYMPTOTICALLY_STABLE ? "Mukherjee and Chen's theorem"
		 : "Chetaev's theorem in its higher-derivative form (V > 0 arbitrarily near 0)",
		 gb_lyapunov_verdict_name(c->verdict));
}

/* zero_set: where Vdot vanishes, and the derivatives of V there. */
static gb_status gb_stab_enc_zero_set(json_t *lf, const char *base,
				      const gb_lyapunov_check *c, gb_problem *p)
{
	char zb[160], db[200];
	json_t *z = json_object(), *basis = NULL, *ders = NULL;
	gb_status rc;
	int k;

	gb_pointer_join(zb, sizeof zb, base, "zero_set");
	rc = gb_enc_set_new(lf, base, "zero_set", z, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(z, zb, "dimension", json_integer((json_int_t)c->null_dim),
				    p);
	if (rc == GB_OK) {
		gb_pointer_join(db, sizeof db, zb, "basis");
		rc = gb_enc_rows3(&c->null_basis[0][0], c->null_dim, db, &basis, p);
	}
	if (rc == GB_OK)
		rc = gb_enc_set_new(z, zb, "basis", basis, p);
	if (rc == GB_OK) {
		ders = json_array();
		rc = gb_enc_set_new(z, zb, "derivatives", ders, p);
	}
	for (k = 1; rc == GB_OK && c->null_dim > 0 && k <= GB_STABILITY_KMAX; k++) {
		json_t *d = json_object();
		char ib[220];

		gb_pointer_join(db, sizeof db, zb, "derivatives");
		gb_pointer_index(ib, sizeof ib, db, (size_t)(k - 1));
		if (d == NULL || json_array_append_new(ders, d) != 0) {
			json_decref(d);
			rc = gb_stab_nomem(p);
			break;
		}
		rc = gb_enc_set_new(d, ib, "order", json_integer(k), p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(d, ib, "min", c->range[k][0], p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(d, ib, "max", c->range[k][1], p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(d, ib, "zero_tolerance", c->form_tol[k], p);
	}
	if (rc == GB_OK)
		rc = gb_enc_set_new(lf, base, "first_nonzero_order", json_integer(c->order), p);
	return rc;
}

static gb_status gb_stab_enc_lyapunov(json_t *eqo, const char *eb, const gb_lyapunov_check *c,
				      int e, gb_problem *p)
{
	char base[128], arg[1024];
	json_t *lf = json_object();
	gb_status rc;

	gb_pointer_join(base, sizeof base, eb, "lyapunov_function");
	rc = gb_enc_set_new(eqo, eb, "lyapunov_function", lf, p);
	if (rc == GB_OK)
		rc = gb_stab_enc_text(lf, base, "convention", "V(y) = y^T V y and Vdot(y) = "
				      "y^T Vdot y, y = x - equilibrium; Vdot = V A + A^T V is the "
				      "derivative along y' = A y, A the unforced Jacobian (gamma = "
				      "0); V is the paper's (section 3, with m g0 h = J11)", p);
	if (rc == GB_OK)
		rc = gb_stab_enc_matrix(lf, base, "V", c->V, p);
	if (rc == GB_OK)
		rc = gb_enc_set_reals(lf, base, "sylvester_minors", c->minors, 3, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(lf, base, "positive_definite",
				    json_boolean(c->positive_definite), p);
	if (rc == GB_OK)
		rc = gb_enc_set_reals(lf, base, "V_eigenvalues", c->V_eig, 3, p);
	if (rc == GB_OK)
		rc = gb_stab_enc_matrix(lf, base, "Vdot", c->Vdot, p);
	if (rc == GB_OK)
		rc = gb_enc_set_reals(lf, base, "Vdot_eigenvalues", c->Vdot_eig, 3, p);
	if (rc == GB_OK)
		rc = gb_stab_enc_matrix(lf, base, "paper_Vdot", c->paper_Vdot, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(lf, base, "paper_Vdot_residual", c->paper_residual, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(lf, base, "paper_Vdot_holds", json_boolean(c->paper_holds), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(lf, base, "negative_semidefinite",
				    json_boolean(c->Vdot_sign < 0), p);
	if (rc == GB_OK)
		rc = gb_stab_enc_text(lf, base, "Vdot_sign", gb_stab_sign_name(c->Vdot_sign), p);
	if (rc == GB_OK)
		rc = gb_stab_enc_zero_set(lf, base, c, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(lf, base, "third_derivative_y2", c->V3_y2, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(lf, base, "paper_third_derivative_y2", c->paper_V3_y2, p);
	if (rc == GB_OK)
		rc = gb_stab_enc_text(lf, base, "verdict", gb_lyapunov_verdict_name(c->verdict), p);
	gb_stab_argument(c, e, arg, sizeof arg);
	if (rc == GB_OK)
		rc = gb_stab_enc_text(lf, base, "argument", arg, p);
	if (rc == GB_OK)
		rc = gb_stab_enc_text(lf, base, "paper_notes", e == 1
			? "the paper's positive-definiteness condition J11 J33 - J33^2 > 0 is a "
			  "misprint for J11 J33 - J13^2 > 0 (the (y1, y3) minor; J11 times it is "
			  "the third Sylvester minor of 2 V), the same misprint as in its a; "
			  "its second 'V double dot' is the third derivative (the second vanishes "
			  "on y1 = y3 = 0, as it says one line before)"
			: "the paper says Vdot > 0 for all x; Vdot = k1 x1^2 + k2 x3^2 is only "
			  "positive semidefinite (zero on x1 = x3 = 0), which is why the third "
			  "derivative is needed; V takes positive values along x2", p);
	if (rc == GB_OK)
		rc = gb_stab_enc_text(lf, base, "tolerance", "a form of derivative order k is "
				      "zero when its eigenvalues are within 1e-10 ||V|| ||A||^k "
				      "(max-abs norms); the paper's Vdot holds when max |Vdot - "
				      "paper_Vdot| <= 1e-10 ||V|| ||A||", p);
	return rc;
}

/* The floquet block of one equilibrium. */
static gb_status gb_stab_enc_floquet(json_t *eqo, const char *eb, const gb_floquet *f,
				     gb_problem *p)
{
	char base[128];
	json_t *o = json_object();
	gb_status rc;

	gb_pointer_join(base, sizeof base, eb, "floquet");
	rc = gb_enc_set_new(eqo, eb, "floquet", o, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(o, base, "period", f->T, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(o, base, "modulus_max", f->modulus_max, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(o, base, "growth_bound", f->growth, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, base, "pieces", json_integer((json_int_t)f->pieces), p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(o, base, "log_det", f->log_det, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(o, base, "trace_integral", f->trace_integral, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(o, base, "liouville_residual", f->liouville_residual, p);
	return rc;
}

/* The decisive test of a verdict, in words. */
static void gb_stab_eig_test(const gb_stability_eigen *s, char *buf, size_t size)
{
	snprintf(buf, size, "largest real part %.6g against the margin 1e-12 (1 + |lambda|) = "
		 "%.3g: %s", s->max_re, s->margin, s->verdict == GB_VERDICT_UNSTABLE
		 ? "above it (one eigenvalue in the right half-plane)" : s->verdict ==
		 GB_VERDICT_STABLE ? "every real part below minus its margin" : "within it");
}

static void gb_stab_mu_test(const gb_floquet *f, char *buf, size_t size)
{
	snprintf(buf, size, "largest |mu| = %.6g against 1 +- 1e-8: %s", f->modulus_max,
		 f->verdict == GB_VERDICT_UNSTABLE ? "outside the unit circle" : f->verdict ==
		 GB_VERDICT_STABLE ? "inside the unit circle" : "on it, within the tolerance");
}

static gb_status gb_stab_enc_equilibrium(json_t *arr, int e, double mt, const gb_stab_eq *q,
					 gb_problem *p)
{
	char eb[32], ptr[64], text[512];
	json_t *o = json_object(), *a = NULL;
	double x[3];
	gb_status rc;

	gb_pointer_index(eb, sizeof eb, "/equilibria", (size_t)e);
	if (o == NULL || json_array_append_new(arr, o) != 0)
		return gb_stab_nomem(p);
	gb_stability_equilibrium(mt, e, x);
	rc = gb_stab_enc_text(o, eb, "name", gb_stab_eq_names[e], p);
	if (rc == GB_OK)
		rc = gb_enc_set_reals(o, eb, "state", x, 3, p);
	if (rc == GB_OK)
		rc = gb_stab_enc_matrix(o, eb, "jacobian", q->eig.A, p);
	gb_pointer_join(ptr, sizeof ptr, eb, "eigenvalues");
	if (rc == GB_OK)
		rc = gb_stab_enc_complex(q->eig.lambda, 3, ptr, &a, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, eb, "eigenvalues", a, p);
	if (rc == GB_OK)
		rc = gb_stab_enc_text(o, eb, "verdict", gb_verdict_name(q->eig.verdict), p);
	gb_stab_eig_test(&q->eig, text, sizeof text);
	if (rc == GB_OK)
		rc = gb_stab_enc_text(o, eb, "verdict_test", text, p);
	if (rc == GB_OK)
		rc = gb_stab_enc_lyapunov(o, eb, &q->lyap, e, p);
	gb_pointer_join(ptr, sizeof ptr, eb, "floquet_multipliers");
	if (rc == GB_OK)
		rc = gb_stab_enc_complex(q->flo.mu, 3, ptr, &a, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, eb, "floquet_multipliers", a, p);
	if (rc == GB_OK)
		rc = gb_stab_enc_text(o, eb, "forced_verdict", gb_verdict_name(q->flo.verdict), p);
	gb_stab_mu_test(&q->flo, text, sizeof text);
	if (rc == GB_OK)
		rc = gb_stab_enc_text(o, eb, "forced_verdict_test", text, p);
	if (rc == GB_OK)
		rc = gb_stab_enc_floquet(o, eb, &q->flo, p);
	return rc;
}

/* "torque": the constant torque that holds the equilibria, and what it does. */
static gb_status gb_stab_enc_torque(json_t *doc, const gb_stab_job *sj, gb_problem *p)
{
	json_t *o = json_object();
	char text[512];
	gb_status rc;

	if (o == NULL || json_object_set_new(doc, "torque", o) != 0)
		return gb_stab_nomem(p);
	rc = gb_enc_set_real(o, "/torque", "value", sj->mt, p);
	snprintf(text, sizeof text, "the equilibria of the system with the constant torque "
		 "m = %.10g (from t_on on; gamma = 0): x1 = x3 = 0 and sin beta = m, beta = "
		 "asin m (inverted) and pi - asin m (hanging); the Lyapunov function is the "
		 "quadratic part of -+(E + J11 m beta), whose rate is -k1 x1^2 - k2 x3^2 as "
		 "without the torque", sj->mt);
	if (rc == GB_OK)
		rc = gb_stab_enc_text(o, "/torque", "equilibria", text, p);
	return rc;
}

/* Largest relative difference of a multiplier between the run and its companion. */
static double gb_stab_mu_diff(const gb_floquet *a, const gb_floquet *b)
{
	double d = 0;
	int i;

	for (i = 0; i < 3; i++)
		d = fmax(d, hypot(a->mu[i][0] - b->mu[i][0], a->mu[i][1] - b->mu[i][1]) /
			    hypot(a->mu[i][0], a->mu[i][1]));
	return d;
}

static gb_status gb_stab_enc_accuracy(json_t *doc, const gb_stab_job *sj,
				      const gb_stab_task *t0, gb_problem *p)
{
	const char *b = "/accuracy";
	json_t *acc = json_object();
	double diff = 0, liou = 0;
	gb_status rc = gb_enc_set_new(doc, "", "accuracy", acc, p);
	int e;

	for (e = 0; e < GB_MODEL_NEQUILIBRIA; e++) {
		diff = fmax(diff, gb_stab_mu_diff(&t0->eq[e].flo, &t0->eq[e].companion));
		liou = fmax(liou, t0->eq[e].flo.liouville_residual);
	}
	if (rc == GB_OK)
		rc = gb_stab_enc_text(acc, b, "method", sj->method->name, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(acc, b, "rtol", sj->rtol, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(acc, b, "atol", sj->rtol, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(acc, b, "tolerance", sj->rtol, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(acc, b, "error_estimate", diff, p);
	if (rc == GB_OK)
		rc = gb_stab_enc_text(acc, b, "error_estimate_kind", "largest relative "
				      "difference |mu - mu'| / |mu| of a Floquet multiplier to a "
				      "companion run at 100 times rtol (the companion is the less "
				      "accurate run, so this overestimates the error)", p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(acc, b, "companion_rtol",
				     fmin(GB_STAB_COMPANION * sj->rtol, 1e-4), p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(acc, b, "liouville_residual", liou, p);
	if (rc == GB_OK)
		rc = gb_stab_enc_text(acc, b, "liouville", "|det M / exp(integral of trace J) - "
				      "1|: det M the product of the integrated pieces' "
				      "determinants, the integral by Simpson's rule (64 panels; "
				      "trace J = -(J11 k1 + J33 k2) / (J11 J33 - J13^2) is constant "
				      "at both equilibria)", p);
	if (rc == GB_OK)
		rc = gb_stab_enc_text(acc, b, "multipliers", "the monodromy matrix M in pieces "
				      "of growth at most e^2 each integrated from the identity; "
				      "mu1 the dominant eigenvalue of M, mu1 mu2 that of its second "
				      "compound, mu3 = det M / (mu1 mu2): each accurate relative to "
				      "itself", p);
	if (rc == GB_OK)
		rc = gb_stab_enc_text(acc, b, "eigenvalue_verdict", "marginal when |re| <= "
				      "1e-12 (1 + |lambda|), GSL gsl_eigen_nonsymm with balancing", p);
	if (rc == GB_OK)
		rc = gb_stab_enc_text(acc, b, "multiplier_verdict", "marginal when ||mu| - 1| "
				      "<= 1e-8", p);
	return rc;
}

static gb_status gb_stab_enc_cost(json_t *doc, void *const *outs, size_t n, gb_problem *p)
{
	json_t *cost = json_object();
	gb_status rc = gb_enc_set_new(doc, "", "cost", cost, p);
	unsigned long nfe = 0, steps = 0;
	double wall = 0;
	size_t i;

	for (i = 0; i < n; i++) {
		const gb_stab_task *t = outs[i];

		wall += t->wall_s;
		nfe += t->nfe;
		steps += t->steps;
	}
	if (rc == GB_OK)
		rc = gb_enc_set_real(cost, "/cost", "wall_s", wall, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(cost, "/cost", "rhs_evals", json_integer((json_int_t)nfe), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(cost, "/cost", "steps", json_integer((json_int_t)steps), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(cost, "/cost", "tasks", json_integer((json_int_t)n), p);
	return rc;
}

/* chart.<grid>.<name>: rows of equilibrium e's values from each row task. */
static gb_status gb_stab_enc_rows(json_t *obj, const char *base, const char *key, int e,
				  int verdicts, void *const *outs, size_t nrows, gb_problem *p)
{
	char kb[96], rb[128];
	json_t *rows = json_array();
	gb_status rc = gb_enc_set_new(obj, base, key, rows, p);
	size_t i, j;

	gb_pointer_join(kb, sizeof kb, base, key);
	for (i = 0; i < nrows && rc == GB_OK; i++) {
		const gb_stab_task *t = outs[1 + i];
		json_t *row = NULL;

		gb_pointer_index(rb, sizeof rb, kb, i);
		if (verdicts) {
			row = json_array();
			for (j = 0; row != NULL && j < t->n; j++)
				if (json_array_append_new(row, json_integer(
					t->verdict[(size_t)e * t->n + j])) != 0) {
					json_decref(row);
					row = NULL;
				}
			rc = row != NULL ? GB_OK : gb_stab_nomem(p);
		} else {
			rc = gb_enc_reals(t->modulus + (size_t)e * t->n, t->n, rb, &row, p);
		}
		if (rc == GB_OK && json_array_append_new(rows, row) != 0)
			rc = gb_stab_nomem(p);
	}
	return rc;
}

static gb_status gb_stab_enc_chart(json_t *doc, const gb_stab_job *sj, void *const *outs,
				   size_t n, gb_problem *p)
{
	const char *b = "/chart";
	json_t *c = json_object(), *legend, *vals[2];
	double *g = malloc(sj->gamma.count * sizeof *g), *h = malloc(sj->eta.count * sizeof *h);
	gb_status rc = gb_enc_set_new(doc, "", "chart", c, p);
	char kb[64];
	size_t i;
	int e;

	if (rc == GB_OK && (g == NULL || h == NULL))
		rc = gb_stab_nomem(p);
	for (i = 0; rc == GB_OK && i < sj->gamma.count; i++)
		g[i] = gb_stab_axis_value(&sj->gamma, i);
	for (i = 0; rc == GB_OK && i < sj->eta.count; i++)
		h[i] = gb_stab_axis_value(&sj->eta, i);
	if (rc == GB_OK)
		rc = gb_enc_set_reals(c, b, "gamma", g, sj->gamma.count, p);
	if (rc == GB_OK)
		rc = gb_enc_set_reals(c, b, "eta", h, sj->eta.count, p);
	if (rc == GB_OK)
		rc = gb_stab_enc_text(c, b, "layout", "rows: gamma values, columns: eta values; "
				      "verdicts: -1 stable, 0 marginal, 1 unstable (the forced "
				      "verdict of each equilibrium)", p);
	if (rc == GB_OK) {
		legend = json_object();
		rc = gb_enc_set_new(c, b, "legend", legend, p);
	}
	if (rc == GB_OK)
		rc = gb_stab_enc_text(legend, "/chart/legend", "-1", "stable", p);
	if (rc == GB_OK)
		rc = gb_stab_enc_text(legend, "/chart/legend", "0", "marginal", p);
	if (rc == GB_OK)
		rc = gb_stab_enc_text(legend, "/chart/legend", "1", "unstable", p);
	vals[0] = json_object();
	vals[1] = json_object();
	if (rc == GB_OK)
		rc = gb_enc_set_new(c, b, "verdict", vals[0], p);
	else
		json_decref(vals[0]);
	if (rc == GB_OK)
		rc = gb_enc_set_new(c, b, "modulus_max", vals[1], p);
	else
		json_decref(vals[1]);
	for (e = 0; rc == GB_OK && e < GB_MODEL_NEQUILIBRIA; e++) {
		snprintf(kb, sizeof kb, "/chart/verdict");
		rc = gb_stab_enc_rows(vals[0], kb, gb_stab_eq_names[e], e, 1, outs, n - 1, p);
		snprintf(kb, sizeof kb, "/chart/modulus_max");
		if (rc == GB_OK)
			rc = gb_stab_enc_rows(vals[1], kb, gb_stab_eq_names[e], e, 0, outs, n - 1,
					      p);
	}
	free(g);
	free(h);
	return rc;
}

static gb_status gb_stab_reduce(const void *spec, void *const *outs, size_t n, char **result,
				size_t *len, gb_problem *p)
{
	const gb_stab_job *sj = spec;
	const gb_stab_task *t0 = outs[0];
	json_t *doc = json_object(), *arr = json_array();
	gb_status rc = GB_ENOMEM;
	int e;

	if (doc == NULL) {
		json_decref(arr);
		gb_problem_set(p, 500, "job-failed", NULL, "", "out of memory while encoding");
		goto cleanup;
	}
	rc = gb_stab_enc_text(doc, "", "kind", "stability", p);
	if (rc == GB_OK && sj->torque.kind != GB_TORQUE_NONE)
		rc = gb_stab_enc_torque(doc, sj, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "equilibria", arr, p);
	else
		json_decref(arr);
	for (e = 0; rc == GB_OK && e < GB_MODEL_NEQUILIBRIA; e++)
		rc = gb_stab_enc_equilibrium(arr, e, sj->mt, &t0->eq[e], p);
	if (rc == GB_OK && sj->has_chart)
		rc = gb_stab_enc_chart(doc, sj, outs, n, p);
	if (rc == GB_OK)
		rc = gb_stab_enc_accuracy(doc, sj, t0, p);
	if (rc == GB_OK)
		rc = gb_stab_enc_cost(doc, outs, n, p);
	if (rc == GB_OK)
		rc = gb_enc_dump(doc, result, len, p);
cleanup:
	json_decref(doc);
	return rc;
}

/* The output as bytes (wire.c): the gb_stab_task (equilibria: plain structs), then a
 * chart row's verdicts and moduli. */
static gb_status gb_stab_encode(const void *spec, const void *out, gb_wire *w)
{
	const gb_stab_task *t = out;
	size_t m = GB_MODEL_NEQUILIBRIA * t->n;

	(void)spec;
	gb_wire_put(w, t, sizeof *t);
	if (t->verdict != NULL) {
		gb_wire_put(w, t->verdict, m * sizeof *t->verdict);
		gb_wire_put(w, t->modulus, m * sizeof *t->modulus);
	}
	return w->failed ? GB_ENOMEM : GB_OK;
}

static gb_status gb_stab_decode(const void *spec, size_t i, gb_wire_rd *r, void **out)
{
	const gb_stab_job *sj = spec;
	gb_stab_task *t = calloc(1, sizeof *t);
	int row;
	size_t m;

	*out = NULL;
	if (t == NULL)
		return GB_ENOMEM;
	if (gb_wire_get(r, t, sizeof *t)) {
		free(t);
		return GB_EINVAL;
	}
	row = t->verdict != NULL;
	t->verdict = NULL;
	t->modulus = NULL;
	if (row != (i > 0) || (row && t->n != sj->eta.count) || (!row && t->n != 0)) {
		free(t);
		return GB_EINVAL;
	}
	if (row) {
		m = GB_MODEL_NEQUILIBRIA * t->n;
		if (!gb_wire_has(r, m, sizeof *t->verdict + sizeof *t->modulus)) {
			free(t);
			return GB_EINVAL;
		}
		t->verdict = malloc(m * sizeof *t->verdict);
		t->modulus = malloc(m * sizeof *t->modulus);
		if (t->verdict == NULL || t->modulus == NULL) {
			gb_stab_task_free(t);
			return GB_ENOMEM;
		}
		gb_wire_get(r, t->verdict, m * sizeof *t->verdict);
		gb_wire_get(r, t->modulus, m * sizeof *t->modulus);
	}
	*out = t;
	return GB_OK;
}

const gb_kind gb_kind_stability = {
	.name = "stability",
	.spec_size = sizeof(gb_stab_job),
	.parse = gb_stab_parse,
	.doc = "The two equilibria (inverted, hanging): eigenvalues of the unforced "
	       "linearisation, the paper's Lyapunov functions checked, and the Floquet "
	       "multipliers under the vibrating support; optionally a gamma x eta chart of "
	       "the forced verdicts.",
	.fields = gb_stability_rows,
	.clear = NULL,
	.ntasks = gb_stab_ntasks,
	.run_task = gb_stab_run_task,
	.free_task = gb_stab_task_free,
	.reduce = gb_stab_reduce,
	.task_size = sizeof(gb_stab_task),
	.encode_task = gb_stab_encode,
	.decode_task = gb_stab_decode,
	.report_task = gb_stab_report_task,
};
