/*
 * lyapunov.c: the lyapunov job: the full spectrum of the 3-dimensional flow by the QR
 * method (core/lyapunov.h), at one parameter point or over a sweep (the paper's Figs 4
 * and 5).
 *
 * Its fields: gb_lyapunov_rows below (`gimbal fields lyapunov`).
 *
 * Tasks: one, or with a sweep in fixed mode one per group of GB_LYA_GROUP consecutive
 * values (fixed groups: the results do not depend on the number of workers). A group
 * runs in SIMD lanes (core/batch_tangent.h) when the method allows it (dop853 with rtol
 * and atol only), else value by value; a follow sweep is one task, value by value
 * (each value starts from the previous one's end).
 */
#include "api/desc.h"

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/batch_tangent.h"
#include "core/lyapunov.h"

#define GB_LYA_WORK_MAX 5e6     /* values x (transient + periods) of one job */
#define GB_LYA_GROUP 8          /* values a task in a fixed sweep (the widest SIMD group) */

typedef struct gb_lya_job {
	gb_model model;           /* base parameters */
	gb_torque torque;         /* model.torque (GB_TORQUE_NONE: none) */
	int has_sweep;            /* a sweep was given */
	gb_sweep sweep;           /* its values (one value, the model's, without) */
	double initial[3];        /* start state */
	long transient_periods;   /* before averaging */
	long align_periods;       /* QR steps not averaged, after the transient */
	long periods;             /* averaging length */
	double renormalize;       /* QR interval, tau */
	long blocks;              /* error blocks */
	gb_integrator integ;      /* method */
} gb_lya_job;

static double gb_lya_horizon(const gb_fctx *c)
{
	const gb_lya_job *j = c->spec;

	return (double)(j->transient_periods + j->align_periods + j->periods) * c->T;
}

/*
 * Default rtol 1e-8: the exponents' integration error is far below their statistical
 * error there. Measured (gamma 2.6, chaos: 100 windows of 5 periods, each from the state
 * and frame of a reference run at rtol 1e-12, the windows' exponents against the
 * reference's): mean difference at most 2.1e-7 per tau, rms 2.4e-6, at 1e-8 (1e-9: 1.4e-8
 * and 1.6e-7; 1e-7: 2.9e-6 and 3.1e-5; 1e-6: 9.6e-5 and 9.7e-4), against a
 * statistical error of 1e-3 after some 1500 periods; gamma 2.9 (a 1T orbit): 1.8e-10
 * (1e-9: 1.9e-11). 3354 RHS evaluations a period against 4303 at 1e-9.
 */
static const gb_integrator_rules gb_lya_rules = {
	.allow_error = 0, .default_error = 0, .default_method = &gb_stepper_dop853,
	.default_rtol = 1e-8, .estimate = 0, .horizon = gb_lya_horizon,
	.horizon_ptr = "/periods",
};

/* The work of one job: values x (transient + align + periods). */
static int gb_lya_check_work(gb_fctx *c, const gb_fdesc *f, const char *ptr, gb_problem *p)
{
	const gb_lya_job *j = c->spec;
	size_t nv = j->has_sweep ? j->sweep.count : 1;

	long per = j->transient_periods + j->align_periods + j->periods;

	if ((double)nv * (double)per > GB_LYA_WORK_MAX)
		return gb_problem_set(p, 422, "out-of-range", NULL, "/periods",
				      "%zu values x %ld periods is more than the %g periods one "
				      "job may integrate", nv, per, GB_LYA_WORK_MAX);
	return gb_torque_check_work(&j->torque, (double)per * c->T, (double)nv,
				    "the runs of the job", p);
}

static double gb_lya_renormalize_default(const gb_fdesc *f, const gb_fctx *c)
{
	return c->T / 32;
}

/* renormalize in (0, T], rounded to T / round(T / renormalize) as the core uses it (so
 * that equal jobs share an id); at least as many renormalisations as blocks. */
static int gb_lya_check_renormalize(gb_fctx *c, const gb_fdesc *f, const char *ptr,
				    gb_problem *p)
{
	gb_lya_job *j = c->spec;
	double T = c->T, q;

	if (!(j->renormalize <= T))
		return gb_problem_set(p, 422, "out-of-range", NULL, ptr,
				      "renormalize = %.17g must be in (0, T], T = %.17g",
				      j->renormalize, T);
	q = fmax(1.0, round(T / j->renormalize));
	j->renormalize = T / q;
	if ((double)j->periods * q < (double)j->blocks)
		return gb_problem_set(p, 422, "out-of-range", NULL, "/blocks",
				      "%ld blocks need at least as many renormalisations (%g)",
				      j->blocks, (double)j->periods * q);
	return 0;
}

#define LYA(m) offsetof(gb_lya_job, m)

static const gb_fdesc gb_lya_sweep_rows[] = {
	GB_SWEEP_ROWS(gb_lya_job, sweep, 0, 2.5, 3.1, 61),
	{ .name = NULL }
};

static const double gb_lya_initial[3] = { 1.0, 3.0, 0.0 };
static const gb_model_arg gb_lya_model_arg = { LYA(torque) };

const gb_fdesc gb_lyapunov_rows[] = {
	{ .name = "kind", .type = GB_F_KIND },
	{ .name = "model", .type = GB_F_CUSTOM, .off = LYA(model), .custom = &gb_fc_model,
	  .arg = &gb_lya_model_arg },
	{ .name = "sweep", .type = GB_F_OBJECT, .sub = gb_lya_sweep_rows,
	  .given_off = LYA(has_sweep), .doc = "A sweep over one model parameter (the paper's "
	  "Figs 4 and 5); absent: the model's point alone.",
	  .form = "{\"label\":\"Sweep (Figs 4, 5)\",\"toggle\":true}" },
	{ .name = "initial", .type = GB_F_STATE, .off = LYA(initial),
	  .dflt_state = gb_lya_initial, .doc = "The state at tau = 0.",
	  .form = "{\"group\":\"Averaging\"}" },
	{ .name = "transient_periods", .type = GB_F_INTEGER, .off = LYA(transient_periods),
	  .flags = GB_FD_MIN | GB_FD_MAX, .lo = 0, .hi = 100000, .dflt = 300,
	  .doc = "Forcing periods integrated before the averaging.",
	  .form = "{\"group\":\"Averaging\"}" },
	{ .name = "align_periods", .type = GB_F_INTEGER, .off = LYA(align_periods),
	  .flags = GB_FD_MIN | GB_FD_MAX | GB_FD_OMIT_DEFAULT, .lo = 0, .hi = 100000,
	  .dflt = 10, .doc = "Forcing periods after the transient with the QR steps but not "
	  "averaged: the tangent frame turns onto the Lyapunov directions, so that its "
	  "start-up neither biases the exponents nor inflates their errors (see bias).",
	  .form = "{\"group\":\"Averaging\"}" },
	{ .name = "periods", .type = GB_F_INTEGER, .off = LYA(periods),
	  .flags = GB_FD_MIN | GB_FD_MAX, .lo = 1, .hi = 1000000, .dflt = 500,
	  .doc = "Forcing periods averaged (values x (transient_periods + periods) at most "
	  "5e6, align_periods included).", .form = "{\"group\":\"Averaging\"}" },
	{ .name = "blocks", .type = GB_F_INTEGER, .off = LYA(blocks),
	  .flags = GB_FD_MIN | GB_FD_MAX, .lo = 2, .hi = 1000, .dflt = 10,
	  .check = gb_lya_check_work, .doc = "Blocks of the averaging whose spread gives "
	  "each exponent's error.", .form = "{\"group\":\"Averaging\"}" },
	{ .name = "renormalize", .type = GB_F_NUMBER, .off = LYA(renormalize),
	  .flags = GB_FD_MIN | GB_FD_MIN_OPEN, .lo = 0, .dflt_rule = gb_lya_renormalize_default,
	  .dflt_doc = "T / 32", .check = gb_lya_check_renormalize, .doc = "Interval of the "
	  "QR renormalisation, in (0, T], rounded to T / round(T / renormalize).",
	  .form = "{\"group\":\"Averaging\",\"placeholder\":\"T/32\"}" },
	{ .name = "integrator", .type = GB_F_CUSTOM, .off = LYA(integ),
	  .custom = &gb_fc_integrator, .arg = &gb_lya_rules, .doc = "A method and its "
	  "tolerances (no error-targeted mode, no estimate field). Default dop853, rtol "
	  "1e-8, atol rtol / 100.", .form = "{\"label\":\"Integrator\"}" },
	{ .name = NULL }
};

static int gb_lya_parse(const json_t *root, void *spec, gb_problem *p)
{
	gb_fctx c = { .root = root, .spec = spec };

	return gb_desc_parse(gb_lyapunov_rows, root, "", &c, p);
}

static void gb_lya_clear(void *spec)
{
	gb_sweep_clear(&((gb_lya_job *)spec)->sweep);
}

static size_t gb_lya_ntasks(const void *spec)
{
	const gb_lya_job *j = spec;

	return j->has_sweep && !j->sweep.follow ? (j->sweep.count + GB_LYA_GROUP - 1) / GB_LYA_GROUP
						: 1;
}

/* A task's output: the results of values [first, first + count). */
typedef struct gb_lya_out {
	size_t first, count;
	gb_lyapunov_result *r;
} gb_lya_out;

static void gb_lya_out_free(void *out)
{
	gb_lya_out *o = out;

	if (o == NULL)
		return;
	free(o->r);
	free(o);
}

typedef struct gb_lya_prog {
	gb_progress_fn fn;
	void *ctx;
	size_t k, n;
	const gb_lyapunov_spec *one;   /* a single run: its stages and periods (else NULL) */
} gb_lya_prog;

/*
 * A single run's stage and forcing period from its fraction f: gb_lyapunov_run gives the
 * transient the share tr = P_tr / (P_tr + 4 (P_align + P)) of its fraction (its periods,
 * state alone, cost about a quarter of a tangent period) and the tangent periods the
 * rest, in proportion; so below tr the period is P_tr f / tr ("transient"), above it
 * P_tr + (P_align + P) (f - tr) / (1 - tr) ("exponents"). test_partial checks it.
 */
static void gb_lya_one_stage(const gb_lyapunov_spec *s, double f, gb_progress_fn fn,
			     void *ctx)
{
	double tr = (double)s->transient_periods /
		    (double)(s->transient_periods + 4 * (s->align_periods + s->periods));

	if (s->transient_periods > 0 && f < tr) {
		gb_report_stage(fn, ctx, "transient", NULL, 0);
		gb_report_period(fn, ctx, (double)s->transient_periods * f / tr);
	} else {
		gb_report_stage(fn, ctx, "exponents", NULL, 0);
		gb_report_period(fn, ctx, (double)s->transient_periods +
				 (double)(s->align_periods + s->periods) *
				 (tr < 1 ? fmax(0.0, f - tr) / (1 - tr) : 0));
	}
}

static int gb_lya_progress(double f, void *ctx)
{
	gb_lya_prog *b = ctx;

	if (b->one != NULL)
		gb_lya_one_stage(b->one, f, b->fn, b->ctx);
	return b->fn(((double)b->k + f) / (double)b->n, b->ctx);
}

/* Value k of a sweep's o as a partial result (gb_report_item): index, value, the
 * exponents with their errors, and the winding. */
static void gb_lya_report(const gb_lya_job *j, const gb_lya_out *o, size_t k,
			  gb_progress_fn progress, void *ctx)
{
	const gb_lyapunov_result *r = &o->r[k];
	json_t *item;

	if (!j->has_sweep)
		return;
	item = json_pack("{s:I,s:f,s:[fff],s:[fff],s:f}", "index", (json_int_t)(o->first + k),
			 "value", j->sweep.values[o->first + k], "exponents", r->exponents[0],
			 r->exponents[1], r->exponents[2], "error", r->error[0], r->error[1],
			 r->error[2], "winding", r->winding);
	gb_report_item(progress, ctx, item);
	json_decref(item);
}

/* gb_kind.report_task: every value of a finished task (a sweep's), as the task does. */
static void gb_lya_report_task(const void *spec, size_t i, const void *out,
			       gb_progress_fn progress, void *ctx)
{
	const gb_lya_out *o = out;
	size_t k;

	(void)i;
	for (k = 0; k < o->count; k++)
		gb_lya_report(spec, o, k, progress, ctx);
}

static gb_status gb_lya_task(const void *spec, size_t i, gb_progress_fn progress, void *ctx,
			     void **out, gb_problem *p)
{
	const gb_lya_job *j = spec;
	gb_lya_out *o = calloc(1, sizeof *o);
	gb_lya_prog bp = { progress, ctx, 0, 1, NULL };
	gb_lyapunov_spec s;
	gb_error err = {0};
	gb_status rc = GB_OK;
	size_t k;
	int batched;

	*out = NULL;
	if (o == NULL)
		goto nomem;
	o->first = j->has_sweep && !j->sweep.follow ? i * GB_LYA_GROUP : 0;
	o->count = !j->has_sweep ? 1 : j->sweep.follow ? j->sweep.count
		   : j->sweep.count - o->first < GB_LYA_GROUP ? j->sweep.count - o->first
		   : GB_LYA_GROUP;
	o->r = calloc(o->count, sizeof *o->r);
	if (o->r == NULL)
		goto nomem;
	memset(&s, 0, sizeof s);
	s.model = j->model;
	s.torque = j->torque;
	memcpy(s.initial, j->initial, sizeof s.initial);
	s.transient_periods = j->transient_periods;
	s.align_periods = j->align_periods;
	s.periods = j->periods;
	s.renormalize = j->renormalize;
	s.blocks = (int)j->blocks;
	s.method = j->integ.method;
	s.ode = j->integ.ode;
	bp.n = o->count;
	batched = j->has_sweep && !j->sweep.follow &&
		  gb_batch_lyapunov_supported(&s);
	if (batched) {
		gb_lyapunov_spec *ls = calloc(o->count, sizeof *ls);

		if (ls == NULL)
			goto nomem;
		for (k = 0; k < o->count; k++) {
			ls[k] = s;
			gb_sweep_apply(j->sweep.parameter, j->sweep.values[o->first + k],
				       &ls[k].model, &ls[k].torque);
		}
		bp.n = 1;
		gb_report_stage(progress, ctx, "sweep", gb_sweep_parameter_names[j->sweep.parameter],
				j->sweep.values[o->first]);
		rc = gb_batch_lyapunov_run(ls, o->count, GB_BATCH_AUTO,
					   progress ? gb_lya_progress : NULL, &bp, o->r, &err);
		free(ls);
		if (rc != GB_OK)
			gb_core_failed(rc, &err, p);
		for (k = 0; rc == GB_OK && k < o->count; k++)
			gb_lya_report(j, o, k, progress, ctx);
	}
	if (!j->has_sweep)
		bp.one = &s;
	for (k = 0; !batched && k < o->count && rc == GB_OK; k++) {
		bp.k = k;
		if (j->has_sweep) {
			gb_sweep_apply(j->sweep.parameter, j->sweep.values[o->first + k], &s.model,
				       &s.torque);
			gb_report_stage(progress, ctx, "sweep",
					gb_sweep_parameter_names[j->sweep.parameter],
					j->sweep.values[o->first + k]);
		}
		rc = gb_lyapunov_run(&s, progress ? gb_lya_progress : NULL, &bp, &o->r[k], &err);
		if (rc != GB_OK)
			gb_core_failed(rc, &err, p);
		else
			gb_lya_report(j, o, k, progress, ctx);
		if (rc == GB_OK && j->has_sweep && j->sweep.follow)  /* on along the branch */
			memcpy(s.initial, o->r[k].end, sizeof s.initial);
	}
	if (rc != GB_OK) {
		gb_lya_out_free(o);
		return rc;
	}
	*out = o;
	return GB_OK;
nomem:
	gb_lya_out_free(o);
	gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
	return GB_ENOMEM;
}

static gb_status gb_lya_acc(json_t *doc, const gb_lya_job *j, const gb_lyapunov_result *r,
			    unsigned long nfe, unsigned long steps, double wall, size_t n,
			    gb_problem *p)
{
	json_t *acc = json_object(), *cost = json_object();
	const char *a = "/accuracy";
	gb_status rc = gb_enc_set_new(doc, "", "accuracy", acc, p);

	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "cost", cost, p);
	else
		json_decref(cost);
	if (rc == GB_OK)
		rc = gb_integrator_encode(acc, a, &j->integ, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(acc, a, "renormalize", r->renormalize, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(acc, a, "blocks", json_integer(r->blocks), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(acc, a, "error_estimate_kind", json_string(
			"error: the standard error of the exponent over equal blocks of the "
			"averaging time (sd / sqrt(blocks)), the statistical error; bias: half the "
			"first half's mean less the second half's, an estimate of the start-up "
			"bias left after align_periods (noise of about error on a fluctuating "
			"orbit); sum_rule compares the sum of the exponents with the mean "
			"divergence integrated separately"), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(acc, a, "align_periods", json_integer(j->align_periods), p);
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

static gb_status gb_lya_reduce(const void *spec, void *const *outs, size_t n, char **result,
			       size_t *len, gb_problem *p)
{
	const gb_lya_job *j = spec;
	size_t nv = j->has_sweep ? j->sweep.count : 1, t, k, v = 0;
	gb_lyapunov_result *all = calloc(nv, sizeof *all);
	double *ex = calloc(3 * nv, sizeof *ex), *er = calloc(3 * nv, sizeof *er);
	double *bi = calloc(3 * nv, sizeof *bi);
	double *wi = calloc(nv, sizeof *wi), *su = calloc(nv, sizeof *su);
	double *dv = calloc(nv, sizeof *dv);
	json_t *doc = json_object();
	unsigned long nfe = 0, steps = 0;
	double wall = 0;
	gb_status rc = GB_OK;

	if (!all || !ex || !er || !bi || !wi || !su || !dv || !doc) {
		rc = GB_ENOMEM;
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		goto out;
	}
	for (t = 0; t < n; t++) {
		const gb_lya_out *o = outs[t];

		for (k = 0; k < o->count; k++, v++) {
			const gb_lyapunov_result *r = &o->r[k];

			all[v] = *r;
			memcpy(ex + 3 * v, r->exponents, 3 * sizeof(double));
			memcpy(er + 3 * v, r->error, 3 * sizeof(double));
			memcpy(bi + 3 * v, r->bias, 3 * sizeof(double));
			wi[v] = r->winding;
			su[v] = r->sum;
			dv[v] = r->divergence;
			nfe += r->stats.nfe;
			steps += r->stats.accepted + r->stats.rejected;
			wall += r->wall_s;
		}
	}
	rc = gb_enc_set_new(doc, "", "kind", json_string("lyapunov"), p);
	if (rc == GB_OK && j->has_sweep) {
		json_t *a = NULL, *b = NULL, *c = NULL;

		rc = gb_enc_set_new(doc, "", "parameter",
				    json_string(gb_sweep_parameter_names[j->sweep.parameter]), p);
		if (rc == GB_OK)
			rc = gb_enc_set_reals(doc, "", "values", j->sweep.values, nv, p);
		if (rc == GB_OK)
			rc = gb_enc_rows3(ex, nv, "/exponents", &a, p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(doc, "", "exponents", a, p);
		if (rc == GB_OK)
			rc = gb_enc_rows3(er, nv, "/error", &b, p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(doc, "", "error", b, p);
		if (rc == GB_OK)
			rc = gb_enc_rows3(bi, nv, "/bias", &c, p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(doc, "", "bias", c, p);
		if (rc == GB_OK)
			rc = gb_enc_set_reals(doc, "", "winding", wi, nv, p);
		if (rc == GB_OK) {
			json_t *sr = json_object();

			rc = gb_enc_set_new(doc, "", "sum_rule", sr, p);
			if (rc == GB_OK)
				rc = gb_enc_set_reals(sr, "/sum_rule", "sum", su, nv, p);
			if (rc == GB_OK)
				rc = gb_enc_set_reals(sr, "/sum_rule", "divergence", dv, nv, p);
		}
	} else if (rc == GB_OK) {
		json_t *sr = json_object();

		rc = gb_enc_set_reals(doc, "", "exponents", ex, 3, p);
		if (rc == GB_OK)
			rc = gb_enc_set_reals(doc, "", "error", er, 3, p);
		if (rc == GB_OK)
			rc = gb_enc_set_reals(doc, "", "bias", bi, 3, p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(doc, "", "winding", wi[0], p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(doc, "", "sum_rule", sr, p);
		else
			json_decref(sr);
		if (rc == GB_OK)
			rc = gb_enc_set_real(sr, "/sum_rule", "sum", su[0], p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(sr, "/sum_rule", "divergence", dv[0], p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(sr, "/sum_rule", "difference", su[0] - dv[0], p);
	}
	if (rc == GB_OK)
		rc = gb_lya_acc(doc, j, &all[0], nfe, steps, wall, n, p);
	if (rc == GB_OK)
		rc = gb_enc_dump(doc, result, len, p);
out:
	json_decref(doc);
	free(all);
	free(ex);
	free(er);
	free(bi);
	free(wi);
	free(su);
	free(dv);
	return rc;
}

/* The output as bytes (wire.c): the gb_lya_out, then its results (plain structs). */
static gb_status gb_lya_encode(const void *spec, const void *out, gb_wire *w)
{
	const gb_lya_out *o = out;

	(void)spec;
	gb_wire_put(w, o, sizeof *o);
	gb_wire_put(w, o->r, o->count * sizeof *o->r);
	return w->failed ? GB_ENOMEM : GB_OK;
}

static gb_status gb_lya_decode(const void *spec, size_t i, gb_wire_rd *r, void **out)
{
	const gb_lya_job *j = spec;
	size_t values = j->has_sweep ? j->sweep.count : 1;
	gb_lya_out *o = calloc(1, sizeof *o);

	(void)i;
	*out = NULL;
	if (o == NULL)
		return GB_ENOMEM;
	if (gb_wire_get(r, o, sizeof *o) || o->count == 0 || o->count > values ||
	    o->first > values - o->count || !gb_wire_has(r, o->count, sizeof *o->r)) {
		free(o);
		return GB_EINVAL;
	}
	o->r = malloc(o->count * sizeof *o->r);
	if (o->r == NULL) {
		free(o);
		return GB_ENOMEM;
	}
	gb_wire_get(r, o->r, o->count * sizeof *o->r);
	*out = o;
	return GB_OK;
}

const gb_kind gb_kind_lyapunov = {
	.name = "lyapunov",
	.spec_size = sizeof(gb_lya_job),
	.parse = gb_lya_parse,
	.doc = "The three Lyapunov exponents of the flow by the QR method, with their errors "
	       "from block statistics, at one parameter point or over a sweep (the paper's "
	       "Figs 4 and 5).",
	.fields = gb_lyapunov_rows,
	.clear = gb_lya_clear,
	.ntasks = gb_lya_ntasks,
	.run_task = gb_lya_task,
	.free_task = gb_lya_out_free,
	.reduce = gb_lya_reduce,
	.task_size = sizeof(gb_lya_out),
	.encode_task = gb_lya_encode,
	.decode_task = gb_lya_decode,
	.report_task = gb_lya_report_task,
};
