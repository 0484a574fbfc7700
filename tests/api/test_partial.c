/*
 * test_partial.c: what a task reports to its sink (api.h, gb_task_sink): the finished
 * values of a sweep as items, and its stages.
 *
 * Reference: the job's own result. A fixed bifurcation sweep (batched: groups of 8) and a
 * stability chart are run task by task through gb_job_run_task_sink, the items kept; the
 * same tasks are reduced to the result text, and every item must hold exactly the
 * result's numbers for its index (the same doubles, written with 17 digits both ways):
 * value, period, winding and section points of a bifurcation value; gamma, verdicts and
 * moduli of a chart row. Each value is listed once, and the stage names the swept
 * parameter at a value of the sweep. Without a sink the result is the same (its cost
 * block, the runs' own wall times, aside).
 *
 * The stages and periods of simulate and control against the progress fraction: where
 * a run's fraction is tau / t_end, the period reached is the fraction times the run's
 * periods (see test_simulate_stages and test_control_stages).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "api/api.h"
#include "tests/test.h"

#define MAX_ITEMS 256

typedef struct sink_log {
	json_t *items[MAX_ITEMS];   /* the items, parsed */
	size_t n;
	int stages;                 /* stage reports */
	char stage[32], param[32];  /* the last one */
	double value;
} sink_log;

static void on_item(const char *json, size_t len, void *ctx)
{
	sink_log *l = ctx;

	if (l->n < MAX_ITEMS)
		l->items[l->n++] = json_loadb(json, len, 0, NULL);
}

static void on_stage(const char *stage, const char *param, double value, void *ctx)
{
	sink_log *l = ctx;

	l->stages++;
	snprintf(l->stage, sizeof l->stage, "%s", stage);
	snprintf(l->param, sizeof l->param, "%s", param ? param : "");
	l->value = value;
}

/* Run every task of spec with the sink (log) or without (NULL); the result text. */
static char *run_tasks(const char *spec, sink_log *log)
{
	gb_task_sink sink = { .item = on_item, .stage = on_stage, .ctx = log };
	gb_problem p;
	gb_job *job = gb_job_parse(spec, strlen(spec), &p);
	gb_task_result **res = NULL;
	char *text = NULL;
	size_t i, n = 0, len;

	GB_CHECK(job != NULL, "spec parses: %s", job ? "" : p.detail);
	if (job == NULL)
		return NULL;
	n = gb_job_ntasks(job);
	res = calloc(n, sizeof *res);
	for (i = 0; res != NULL && i < n; i++)
		if (gb_job_run_task_sink(job, i, NULL, NULL, log ? &sink : NULL, &res[i], &p) !=
		    GB_OK) {
			GB_CHECK(0, "task %zu: %s", i, p.detail);
			goto out;
		}
	if (res != NULL && gb_job_reduce(job, res, &text, &len, &p) != GB_OK)
		GB_CHECK(0, "reduce: %s", p.detail);
out:
	for (i = 0; res != NULL && i < n; i++)
		gb_task_result_free(res[i]);
	free(res);
	gb_job_free(job);
	return text;
}

static void log_clear(sink_log *l)
{
	size_t i;

	for (i = 0; i < l->n; i++)
		json_decref(l->items[i]);
	l->n = 0;
}

static void test_bifurcation_fixed(void)
{
	static const char spec[] = "{\"kind\":\"bifurcation\",\"parameter\":\"gamma\","
		"\"from\":2.9,\"to\":3.0,\"count\":12,\"mode\":\"fixed\",\"transient_periods\":40,"
		"\"sample_periods\":8}";
	sink_log log = { .n = 0 };
	char *with = run_tasks(spec, &log), *without = run_tasks(spec, NULL);
	json_t *res = with ? json_loads(with, 0, NULL) : NULL;
	json_t *res0 = without ? json_loads(without, 0, NULL) : NULL;
	int seen[12] = { 0 };
	size_t i;


	/* the result's wall times are the runs' own: the rest must be equal */
	json_object_del(res, "cost");
	json_object_del(res0, "cost");
	GB_CHECK(res != NULL && res0 != NULL && json_equal(res, res0),
		 "the sink changes nothing in the result (its cost block aside)");
	json_decref(res0);
	GB_CHECK(res != NULL && log.n == 12, "12 items (%zu)", log.n);
	for (i = 0; res != NULL && i < log.n; i++) {
		json_t *it = log.items[i];
		json_int_t k = json_integer_value(json_object_get(it, "index"));

		GB_CHECK(k >= 0 && k < 12 && !seen[k]++, "item %zu: index %lld once", i,
			 (long long)k);
		if (k < 0 || k >= 12)
			continue;
		GB_CHECK(json_equal(json_object_get(it, "value"),
				    json_array_get(json_object_get(res, "values"), (size_t)k)) &&
			 json_equal(json_object_get(it, "period"),
				    json_array_get(json_object_get(res, "period"), (size_t)k)) &&
			 json_equal(json_object_get(it, "winding"),
				    json_array_get(json_object_get(res, "winding"), (size_t)k)) &&
			 json_equal(json_object_get(it, "points"),
				    json_array_get(json_object_get(res, "points"), (size_t)k)),
			 "item of value %lld: the result's value, period, winding and points, "
			 "exactly", (long long)k);
	}
	GB_CHECK(log.stages >= 2 && strcmp(log.stage, "sweep") == 0 &&
		 strcmp(log.param, "gamma") == 0 && log.value >= 2.9 && log.value <= 3.0,
		 "stage sweep at a gamma of the sweep (%d reports, last %s %s %g)", log.stages,
		 log.stage, log.param, log.value);
	json_decref(res);
	log_clear(&log);
	free(with);
	free(without);
}

static void test_stability_chart(void)
{
	static const char spec[] = "{\"kind\":\"stability\",\"chart\":{\"gamma\":{\"from\":0.5,"
		"\"to\":1.5,\"count\":3},\"eta\":{\"from\":0.5,\"to\":1,\"count\":2}}}";
	sink_log log = { .n = 0 };
	char *with = run_tasks(spec, &log);
	json_t *res = with ? json_loads(with, 0, NULL) : NULL;
	json_t *chart = json_object_get(res, "chart");
	size_t i;
	int e;

	GB_CHECK(res != NULL && log.n == 3, "3 chart rows (%zu)", log.n);
	for (i = 0; chart != NULL && i < log.n; i++) {
		json_t *it = log.items[i];
		size_t k = (size_t)json_integer_value(json_object_get(it, "index"));

		GB_CHECK(k == i, "rows in task order (%zu)", k);
		GB_CHECK_REL(json_number_value(json_object_get(it, "value")), 0.5 + 0.5 * (double)k,
			     1e-15, "row %zu: gamma", k);
		/* the result's chart: verdict.<equilibrium>[row], in equilibrium order */
		for (e = 0; e < 2; e++) {
			json_t *v = json_array_get(json_object_get(it, "verdict"), (size_t)e);
			json_t *m = json_array_get(json_object_get(it, "modulus_max"), (size_t)e);
			void *rv = json_object_iter(json_object_get(chart, "verdict"));
			void *rm = json_object_iter(json_object_get(chart, "modulus_max"));
			int q;

			for (q = 0; q < e; q++) {
				rv = json_object_iter_next(json_object_get(chart, "verdict"), rv);
				rm = json_object_iter_next(json_object_get(chart, "modulus_max"), rm);
			}
			GB_CHECK(json_array_size(v) == 2 && rv != NULL && rm != NULL &&
				 json_equal(v, json_array_get(json_object_iter_value(rv), k)) &&
				 json_equal(m, json_array_get(json_object_iter_value(rm), k)),
				 "row %zu, equilibrium %d: the result's verdicts and moduli", k, e);
		}
	}
	GB_CHECK(strcmp(log.stage, "chart") == 0 && strcmp(log.param, "gamma") == 0,
		 "stage chart at gamma (%s %s)", log.stage, log.param);
	json_decref(res);
	log_clear(&log);
	free(with);
}

/*
 * The stages and periods of a kind that integrates in time, against the fraction its
 * progress reports: every stage and period report is followed by a progress call, whose
 * fraction is then written down with the stage and period in force.
 */
#define MAX_CALLS 100000

typedef struct watch {
	char order[8][32];      /* the stages, in the order first reported */
	int nstage;
	char stage[32];         /* in force */
	double period;          /* in force (-1: none) */
	int period_calls;       /* period reports */
	size_t n;               /* progress calls logged */
	double f[MAX_CALLS], per[MAX_CALLS];
	int at[MAX_CALLS];      /* index into order of the stage in force */
	double spectrum_period; /* the period reported with "spectrum" (-2: no such stage) */
} watch;

static int watch_stage_index(watch *w)
{
	int k;

	for (k = 0; k < w->nstage; k++)
		if (strcmp(w->order[k], w->stage) == 0)
			return k;
	if (w->nstage == 8)
		return -1;
	snprintf(w->order[w->nstage], sizeof w->order[0], "%s", w->stage);
	return w->nstage++;
}

static void watch_on_stage(const char *stage, const char *param, double value, void *ctx)
{
	watch *w = ctx;

	(void)param;
	(void)value;
	snprintf(w->stage, sizeof w->stage, "%s", stage);
	w->period = -1;
	watch_stage_index(w);
}

static void watch_on_period(double period, void *ctx)
{
	watch *w = ctx;

	w->period = period;
	w->period_calls++;
	if (strcmp(w->stage, "spectrum") == 0)
		w->spectrum_period = period;
}

static int watch_progress(double f, void *ctx)
{
	watch *w = ctx;

	if (w->n < MAX_CALLS && w->stage[0] != '\0') {
		w->f[w->n] = f;
		w->per[w->n] = w->period;
		w->at[w->n] = watch_stage_index(w);
		w->n++;
	}
	return 0;
}

/* Run task i of spec with the watch as sink and progress; 0 when it ran. */
static int watch_task(const char *spec, size_t i, watch *w)
{
	gb_task_sink sink = { .stage = watch_on_stage, .ctx = w, .period = watch_on_period };
	gb_task_result *res = NULL;
	gb_problem p;
	gb_job *job = gb_job_parse(spec, strlen(spec), &p);
	int rc;

	memset(w, 0, sizeof *w);
	w->period = -1;
	w->spectrum_period = -2;
	GB_CHECK(job != NULL, "spec parses: %s", job ? "" : p.detail);
	if (job == NULL)
		return -1;
	rc = gb_job_run_task_sink(job, i, watch_progress, w, &sink, &res, &p) == GB_OK ? 0 : -1;
	GB_CHECK(rc == 0, "task %zu runs: %s", i, rc == 0 ? "" : p.detail);
	gb_task_result_free(res);
	gb_job_free(job);
	return rc;
}

/* Index of stage name in w's order, -1 when never reported. */
static int watch_find(const watch *w, const char *name)
{
	int k;

	for (k = 0; k < w->nstage; k++)
		if (strcmp(w->order[k], name) == 0)
			return k;
	return -1;
}

/*
 * simulate, rk4 (about 0.4 M steps, so that the clock-paced progress calls come in both
 * stages): without an estimate the fraction is tau / t_end, so the period reached is
 * 40 f exactly (to rounding); "transient" below 20 T, "recording" from there. With the
 * default estimate (prefix: a companion over max(4 T, t_end / 4) = 10 T) and a spectrum,
 * the stages come in the order transient, recording, error estimate, spectrum; the
 * estimate's period is its own run's (from 0, at most 10), the spectrum's none.
 */
static void test_simulate_stages(void)
{
	static const char none[] = "{\"kind\":\"simulate\",\"t_end\":2094.3951023931954,"
		"\"transient\":1047.1975511965977,\"integrator\":{\"method\":\"rk4\","
		"\"h\":0.005235987755982988,\"estimate\":\"none\"}}";
	static const char est[] = "{\"kind\":\"simulate\",\"t_end\":2094.3951023931954,"
		"\"transient\":1047.1975511965977,\"integrator\":{\"method\":\"rk4\","
		"\"h\":0.005235987755982988},\"output\":{\"spectrum\":{\"component\":2,\"segments\":1}}}";
	static watch w;
	double dev = 0, prev = -1;
	int tr, rec, ee, sp, ok_range = 1, mono = 1;
	size_t k;

	if (watch_task(none, 0, &w) != 0)
		return;
	tr = watch_find(&w, "transient");
	rec = watch_find(&w, "recording");
	GB_CHECK(w.nstage == 2 && tr == 0 && rec == 1, "estimate none: stages transient, "
		 "recording (%d stages, first %s)", w.nstage, w.order[0]);
	for (k = 0; k < w.n; k++) {
		dev = fmax(dev, fabs(w.per[k] - 40 * w.f[k]));
		if ((w.at[k] == tr && !(w.per[k] < 20 + 1e-9)) ||
		    (w.at[k] == rec && !(w.per[k] >= 20 - 1e-9 && w.per[k] <= 40 + 1e-9)))
			ok_range = 0;
		if (w.per[k] < prev)
			mono = 0;
		prev = w.per[k];
	}
	GB_CHECK(w.n >= 2 && dev <= 1e-9, "the period is 40 f, the fraction's tau / T "
		 "(%zu calls, largest difference %.3g, tolerance 1e-9)", w.n, dev);
	GB_CHECK(ok_range && mono, "transient below 20 T, recording from 20 T to 40 T, never "
		 "going back in one run");

	if (watch_task(est, 0, &w) != 0)
		return;
	tr = watch_find(&w, "transient");
	rec = watch_find(&w, "recording");
	ee = watch_find(&w, "error estimate");
	sp = watch_find(&w, "spectrum");
	GB_CHECK(tr == 0 && rec == 1 && ee == 2 && sp == 3 && w.nstage == 4,
		 "stages transient, recording, error estimate, spectrum (%d: %s %s %s %s)",
		 w.nstage, w.order[0], w.order[1], w.order[2], w.order[3]);
	GB_CHECK(w.spectrum_period == -1, "the spectrum integrates nothing: no period (%g)",
		 w.spectrum_period);
	ok_range = 1;
	for (k = 0; k < w.n; k++)
		if (w.at[k] == ee && !(w.per[k] >= 0 && w.per[k] <= 10 + 1e-9))
			ok_range = 0;
	GB_CHECK(ok_range, "the error estimate's period is its own run's, in [0, 10]");
}

/*
 * control, constant torque from 20 T for 40 T: the core's fraction is tau / 60 T, so
 * the period is 60 f at every call (one call a period at least, the section times);
 * task 0 is the uncontrolled run, task 1 the controlled one.
 */
static void test_control_stages(void)
{
	static const char spec[] = "{\"kind\":\"control\",\"strategy\":{\"type\":"
		"\"constant_torque\",\"value\":0.05,\"t_on_periods\":20},\"periods\":40,"
		"\"transient_periods\":20}";
	static const char *const names[2] = { "uncontrolled run", "controlled run" };
	static watch w;
	size_t i, k;

	for (i = 0; i < 2; i++) {
		double dev = 0, last = 0;

		if (watch_task(spec, i, &w) != 0)
			return;
		GB_CHECK(w.nstage == 1 && strcmp(w.order[0], names[i]) == 0,
			 "task %zu: stage %s (%d stages, %s)", i, names[i], w.nstage, w.order[0]);
		for (k = 0; k < w.n; k++) {
			dev = fmax(dev, fabs(w.per[k] - 60 * w.f[k]));
			last = w.per[k];
		}
		GB_CHECK(w.n >= 40 && dev <= 1e-9, "task %zu: the period is 60 f (%zu calls, "
			 "largest difference %.3g, tolerance 1e-9)", i, w.n, dev);
		GB_CHECK_ABS(last, 60, 1e-9, "task %zu: the last period is the run's end", i);
	}
}

/*
 * The values of a unit not run now (recorded, or run by a launched process): its bytes
 * reported through gb_job_unit_items give the very texts its run reported, in order; bytes
 * cut short, or given as a unit the job does not have, are refused and report nothing.
 */
static void test_unit_items(const char *spec, const char *what)
{
	sink_log ran = { .n = 0 }, again = { .n = 0 };
	gb_task_sink s_ran = { .item = on_item, .ctx = &ran };
	gb_task_sink s_again = { .item = on_item, .ctx = &again };
	gb_problem p;
	gb_job *job = gb_job_parse(spec, strlen(spec), &p);
	size_t i, k, n, before;
	int same = 1, refused = 1;

	GB_CHECK(job != NULL, "%s parses", what);
	if (job == NULL)
		return;
	n = gb_job_nunits(job);
	GB_CHECK(gb_job_units_are_tasks(job) && n >= 2, "%s: %zu units, tasks", what, n);
	for (i = 0; i < n; i++) {
		unsigned char *bytes = NULL;
		size_t len = 0;

		before = ran.n;
		if (gb_job_run_unit_sink(job, i, NULL, NULL, &s_ran, &bytes, &len, &p) != GB_OK) {
			GB_CHECK(0, "%s: unit %zu: %s", what, i, p.detail);
			break;
		}
		GB_CHECK(gb_job_unit_items(job, i, bytes, len, &s_again) == GB_OK,
			 "%s: unit %zu's bytes read", what, i);
		if (again.n != ran.n)
			same = 0;
		for (k = before; same && k < ran.n; k++)
			same = json_equal(ran.items[k], again.items[k]);
		before = again.n;
		if (gb_job_unit_items(job, i, bytes, len - 1, &s_again) != GB_EINVAL ||
		    gb_job_unit_items(job, n, bytes, len, &s_again) != GB_EINVAL ||
		    again.n != before)
			refused = 0;
		free(bytes);
	}
	GB_CHECK(ran.n > 0 && same, "%s: the recorded bytes list the run's %zu values, the same "
		 "texts in the same order", what, ran.n);
	GB_CHECK(refused, "%s: bytes cut short, or of no unit of the job, are refused, "
		 "listing nothing", what);
	log_clear(&ran);
	log_clear(&again);
	gb_job_free(job);
}

/*
 * lyapunov, one run (no sweep): "transient" over its 60 state-only periods, then
 * "exponents" over align_periods + periods (10 + 200); the period never goes back, stays
 * below 60 in the transient, within [60, 270] after it, and reaches the end at the last
 * call's fraction (the fraction's share of the transient, api/lyapunov.c, inverted).
 */
static void test_lyapunov_stages(void)
{
	static const char spec[] = "{\"kind\":\"lyapunov\",\"transient_periods\":60,"
		"\"align_periods\":10,\"periods\":200,\"integrator\":{\"method\":\"rk4\","
		"\"h\":0.0020943951023931952}}";
	static watch w;
	double prev = -1;
	int tr, ex, ok_range = 1, mono = 1;
	size_t k;

	if (watch_task(spec, 0, &w) != 0)
		return;
	tr = watch_find(&w, "transient");
	ex = watch_find(&w, "exponents");
	GB_CHECK(w.nstage == 2 && tr == 0 && ex == 1, "lyapunov: stages transient, exponents "
		 "(%d stages, first %s)", w.nstage, w.nstage > 0 ? w.order[0] : "none");
	for (k = 0; k < w.n; k++) {
		if ((w.at[k] == tr && !(w.per[k] >= 0 && w.per[k] < 60 + 1e-9)) ||
		    (w.at[k] == ex && !(w.per[k] >= 60 - 1e-9 && w.per[k] <= 270 + 1e-9)))
			ok_range = 0;
		if (w.per[k] < prev - 1e-9)
			mono = 0;
		prev = w.per[k];
	}
	GB_CHECK(w.n >= 2 && ok_range && mono, "lyapunov: transient below 60 T, exponents "
		 "from 60 T to 270 T, never going back (%zu calls)", w.n);
}

/* A continuation's stages: the continued parameter's value at each step. */
typedef struct cont_log {
	int n, other;               /* "continuation" reports with gamma, with anything else */
	double lo, hi, first;
} cont_log;

static void cont_on_stage(const char *stage, const char *param, double value, void *ctx)
{
	cont_log *c = ctx;

	if (strcmp(stage, "continuation") != 0 || param == NULL)
		return;
	if (strcmp(param, "gamma") != 0) {
		c->other++;
		return;
	}
	if (c->n++ == 0)
		c->lo = c->hi = c->first = value;
	c->lo = fmin(c->lo, value);
	c->hi = fmax(c->hi, value);
}

/*
 * ihb continuation (shooting, R- from gamma 2.95 over [2.86, 3.08], 20 points at most):
 * its "continuation" stage names gamma with the value of each step's last point, so the
 * values lie in the continued range, start at the solution's gamma and move along it.
 */
static void test_continuation_stages(void)
{
	static const char spec[] = "{\"kind\":\"ihb\",\"method\":\"shooting\",\"model\":"
		"{\"gamma\":2.95},\"initial\":[-2,-3,-3],\"max_points\":4,\"integrator\":"
		"{\"method\":\"dop853\",\"rtol\":1e-8},\"continuation\":{\"parameter\":\"gamma\","
		"\"from\":2.86,\"to\":3.08,\"max_points\":20,\"max_period\":1}}";
	cont_log c = { 0, 0, 0, 0, 0 };
	gb_task_sink sink = { .stage = cont_on_stage, .ctx = &c };
	gb_task_result *res = NULL;
	gb_problem p;
	gb_job *job = gb_job_parse(spec, strlen(spec), &p);

	GB_CHECK(job != NULL, "continuation spec parses: %s", job ? "" : p.detail);
	if (job == NULL)
		return;
	GB_CHECK(gb_job_run_task_sink(job, 0, NULL, NULL, &sink, &res, &p) == GB_OK,
		 "continuation runs: %s", p.detail);
	GB_CHECK(c.n >= 3 && c.other == 0, "continuation: %d stage reports at gamma (%d with "
		 "another parameter)", c.n, c.other);
	GB_CHECK(fabs(c.first - 2.95) < 1e-9, "the first value is the solution's gamma: %.12g",
		 c.first);
	GB_CHECK(c.lo >= 2.86 - 1e-9 && c.hi <= 3.08 + 1e-9 && c.hi - c.lo > 1e-3,
		 "the values move inside [2.86, 3.08]: [%.6g, %.6g]", c.lo, c.hi);
	gb_task_result_free(res);
	gb_job_free(job);
}

int main(void)
{
	test_bifurcation_fixed();
	test_stability_chart();
	test_unit_items("{\"kind\":\"bifurcation\",\"parameter\":\"gamma\",\"from\":2.9,"
			"\"to\":3.0,\"count\":12,\"mode\":\"fixed\",\"transient_periods\":40,"
			"\"sample_periods\":8}", "bifurcation");
	test_unit_items("{\"kind\":\"lyapunov\",\"periods\":40,\"transient_periods\":10,"
			"\"sweep\":{\"parameter\":\"gamma\",\"from\":2.5,\"to\":2.6,"
			"\"count\":10,\"mode\":\"fixed\"}}", "lyapunov");
	test_unit_items("{\"kind\":\"stability\",\"chart\":{\"gamma\":{\"from\":0.5,"
			"\"to\":1.5,\"count\":3},\"eta\":{\"from\":0.5,\"to\":1,\"count\":2}}}",
			"stability chart");
	test_simulate_stages();
	test_control_stages();
	test_lyapunov_stages();
	test_continuation_stages();
	return gb_test_done();
}
