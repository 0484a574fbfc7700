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

int main(void)
{
	test_bifurcation_fixed();
	test_stability_chart();
	return gb_test_done();
}
