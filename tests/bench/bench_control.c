/*
 * bench_control.c: `gimbal bench control [--quick] [--rows]`, the open-loop control scan of
 * issue 13 (the paper's Fig. 18 as a job): a Lyapunov sweep over a constant torque,
 * 100 values of model.torque.value in [-0.002, 0.002] at gamma 2.822 from the chaotic
 * state of set O (contract13.md: +0.0243 per tau without a torque), with every
 * exponent to 1e-3.
 *
 * The job goes through the api as the service runs it (gb_job_parse, its tasks: groups
 * of 8 values in SIMD lanes, core/batch_tangent.h, with the torque in the lanes), the
 * tasks pulled from a shared counter by 2 threads as the server's workers pull them,
 * then gb_job_reduce. The averaging length doubles from 1000 periods (--quick: 20
 * values from 500 periods) until the largest block error of any exponent at any value
 * is at most 1e-3 (at most 8000 periods); each run is printed with its wall time, the
 * process's CPU time (all threads: on a shared machine the figure that depends least on
 * the other processes), the max exponent error, and where the largest exponent is
 * positive beyond 3 errors (chaos) and negative. The last length is then run again on
 * one thread (gb_job_run), side by side: the two texts must be identical up to the
 * cost block (results do not depend on the workers), and the wall and CPU times of the
 * two show what the second worker buys on this machine. Then the control kind's scan
 * rows, batched against scalar (bench_rows). Nothing here asserts a timing.
 */
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <jansson.h>

#include "api/api.h"
#include "core/control.h"
#include "tests/bench/bench.h"

static double now(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double thread_cpu_now(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double cpu_now(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct pool {
	const gb_job *job;
	gb_task_result **res;
	size_t n;
	atomic_size_t next;
	atomic_int failed;
} pool;

static void *worker(void *arg)
{
	pool *p = arg;
	gb_problem pr;
	size_t k;

	while ((k = atomic_fetch_add(&p->next, 1)) < p->n)
		if (gb_job_run_task(p->job, k, NULL, NULL, &p->res[k], &pr) != GB_OK)
			atomic_store(&p->failed, 1);
	return NULL;
}

/* The job's result text with its tasks on two threads (NULL on failure). */
static char *run_two(const gb_job *job)
{
	pool p;
	pthread_t th;
	gb_problem pr;
	char *text = NULL;
	size_t i, len;

	p.job = job;
	p.n = gb_job_ntasks(job);
	p.res = calloc(p.n, sizeof *p.res);
	atomic_init(&p.next, 0);
	atomic_init(&p.failed, 0);
	if (p.res == NULL)
		return NULL;
	if (pthread_create(&th, NULL, worker, &p) != 0) {
		free(p.res);
		return NULL;
	}
	worker(&p);
	pthread_join(th, NULL);
	if (!atomic_load(&p.failed) && gb_job_reduce(job, p.res, &text, &len, &pr) != GB_OK)
		text = NULL;
	for (i = 0; i < p.n; i++)
		gb_task_result_free(p.res[i]);
	free(p.res);
	return text;
}

static size_t before_cost(const char *t)
{
	const char *c = strstr(t, "\"cost\":");

	return c ? (size_t)(c - t) : strlen(t);
}

static gb_job *make_job(int count, long periods)
{
	char spec[1024];
	gb_problem p;
	gb_job *j;

	snprintf(spec, sizeof spec, "{\"kind\":\"lyapunov\",\"model\":{\"gamma\":2.822,"
		 "\"torque\":{\"type\":\"constant\",\"value\":0}},\"initial\":[0.12065719425,"
		 "0.371906306461,0.284287959965],\"transient_periods\":300,\"periods\":%ld,"
		 "\"sweep\":{\"parameter\":\"torque.value\",\"mode\":\"fixed\",\"from\":-0.002,"
		 "\"to\":0.002,\"count\":%d}}", periods, count);
	j = gb_job_parse(spec, strlen(spec), &p);
	if (j == NULL)
		fprintf(stderr, "bench control: %s\n", p.detail);
	return j;
}

/*
 * Summary of a result: max errors, the chaotic values (lambda1 > 3 errors), and the
 * first values beyond them on each side (from there on no value is chaotic).
 */
static double summarize(const char *text)
{
	json_t *d = json_loads(text, 0, NULL);
	const json_t *vals = json_object_get(d, "values"), *ex = json_object_get(d, "exponents");
	const json_t *er = json_object_get(d, "error");
	double emax = 0, e1max = 0, lo = INFINITY, hi = -INFINITY, up = NAN, down = NAN;
	size_t i, n = json_array_size(vals), nchaos = 0;
	int k;

	for (i = 0; i < n; i++) {
		double v = json_number_value(json_array_get(vals, i));
		double l1 = json_number_value(json_array_get(json_array_get(ex, i), 0));
		double e1 = json_number_value(json_array_get(json_array_get(er, i), 0));

		for (k = 0; k < 3; k++)
			emax = fmax(emax, json_number_value(json_array_get(json_array_get(er, i),
									   (size_t)k)));
		e1max = fmax(e1max, e1);
		if (l1 > 3 * e1 && l1 > 0) {
			nchaos++;
			lo = fmin(lo, v);
			hi = fmax(hi, v);
		}
	}
	for (i = 0; i < n; i++) {       /* negative from `up` on, and up to `down` */
		double v = json_number_value(json_array_get(vals, i));

		if (v <= hi)
			continue;
		up = v;
		break;
	}
	for (i = n; i-- > 0;) {
		double v = json_number_value(json_array_get(vals, i));

		if (v >= lo)
			continue;
		down = v;
		break;
	}
	printf("    max error: lambda1 %.2e, any exponent %.2e; chaos (lambda1 > 3 errors) at "
	       "%zu of %zu values, torque %.5f .. %.5f; none from m = %.5f up nor from "
	       "m = %.5f down\n", e1max, emax, nchaos, n, nchaos ? lo : NAN,
	       nchaos ? hi : NAN, up, down);
	json_decref(d);
	return emax;
}

/*
 * The control kind's scan rows, batched against scalar (issue 11): L constant torques in
 * [-0.002, 0.002] at 2.822 from set O's start, switched on at 300 T, the exponent over
 * `periods` controlled periods, dop853 rtol 1e-8 atol 1e-10; each row by gb_control_run
 * in turn, then all of them by one gb_control_batch_run, on this thread (its CPU
 * clock), side by side. Printed: both CPU times and their ratio, the largest exponent
 * error of each (the same averaging: the same statistical error), and how many rows
 * agree within 3 combined errors + 1e-3.
 */
static int bench_rows(int L, long periods)
{
	gb_control_spec s[64];
	gb_control_result rs[64], rb[64];
	gb_batch_isa used = GB_BATCH_AUTO;
	gb_error err = {0};
	double c0, cs, cb, es = 0, eb = 0, dmax = 0;
	int k, agree = 0, rc = 0;

	for (k = 0; k < L; k++) {
		gb_control_spec *q = &s[k];
		double T;

		memset(q, 0, sizeof *q);
		gb_model_init_paper(&q->model);
		q->model.gamma = 2.822;
		q->initial[0] = 0.12065719425;
		q->initial[1] = 0.371906306461;
		q->initial[2] = 0.284287959965;
		T = gb_model_period(&q->model);
		q->strategy.kind = GB_CONTROL_CONSTANT_TORQUE;
		q->strategy.value = -0.002 + 0.004 * (double)k / (double)(L - 1);
		q->strategy.t_on = 300 * T;
		q->periods = periods;
		q->exponent_periods = periods;
		q->exponent = 1;
		q->method = &gb_stepper_dop853;
		q->ode.rtol = 1e-8;
		q->ode.atol = 1e-10;
	}
	c0 = thread_cpu_now();
	for (k = 0; k < L && rc == 0; k++)
		if (gb_control_run(&s[k], NULL, NULL, &rs[k], &err) != GB_OK)
			rc = 1;
	cs = thread_cpu_now() - c0;
	if (rc != 0) {
		fprintf(stderr, "bench control: scalar row %d: %s\n", k - 1, err.msg);
		return 1;
	}
	c0 = thread_cpu_now();
	if (gb_control_batch_run(s, (size_t)L, GB_BATCH_AUTO, NULL, NULL, rb, &used,
				 &err) != GB_OK) {
		fprintf(stderr, "bench control: batched rows: %s\n", err.msg);
		for (k = 0; k < L; k++)
			gb_control_result_clear(&rs[k]);
		return 1;
	}
	cb = thread_cpu_now() - c0;
	for (k = 0; k < L; k++) {
		double d = fabs(rs[k].exponent - rb[k].exponent);

		es = fmax(es, rs[k].exponent_error);
		eb = fmax(eb, rb[k].exponent_error);
		dmax = fmax(dmax, d);
		if (d <= 3 * hypot(rs[k].exponent_error, rb[k].exponent_error) + 1e-3)
			agree++;
		else
			printf("    m = %+.6f: scalar %.5f +- %.1e, batched %.5f +- %.1e (end states "
			       "%.3g apart: the two trajectories parted)\n", s[k].strategy.value,
			       rs[k].exponent, rs[k].exponent_error, rb[k].exponent,
			       rb[k].exponent_error, fabs(rs[k].end[0] - rb[k].end[0]) +
			       fabs(rs[k].end[2] - rb[k].end[2]));
		gb_control_result_clear(&rs[k]);
		gb_control_result_clear(&rb[k]);
	}
	printf("  control scan rows (the control kind's scan mode), %d constant torques in "
	       "[-0.002, 0.002], t_on 300 T, %ld periods, dop853 rtol 1e-8, one thread:\n"
	       "    scalar (gb_control_run each): CPU %.2f s, max exponent error %.2e\n"
	       "    batched (%s, gb_control_batch_run): CPU %.2f s, max exponent error %.2e\n"
	       "    CPU ratio scalar / batched %.2f; rows agreeing within 3 errors + 1e-3: "
	       "%d of %d (max |difference| %.2e)\n", L, periods, cs, es,
	       gb_batch_isa_str(used), cb, eb, cs / cb, agree, L, dmax);
	return 0;
}

int gb_bench_control(int argc, char **argv)
{
	int quick = 0, rows = 0, a, count;
	long periods;
	char *t2 = NULL, *t1 = NULL;
	gb_job *j = NULL;
	double w, c, emax = INFINITY;

	for (a = 0; a < argc; a++) {
		quick |= strcmp(argv[a], "--quick") == 0;
		rows |= strcmp(argv[a], "--rows") == 0;
	}
	if (rows)
		return bench_rows(quick ? 8 : 16, quick ? 500 : 1000);
	count = quick ? 20 : 100;
	printf("bench control: lyapunov sweep of %d constant torques in [-0.002, 0.002], gamma "
	       "2.822 (chaotic set O), 300 transient periods, dop853 rtol 1e-8 (batched "
	       "lanes), exponents to 1e-3\n", count);
	for (periods = quick ? 500 : 1000; periods <= 8000; periods *= 2) {
		gb_job_free(j);
		free(t2);
		j = make_job(count, periods);
		if (j == NULL)
			return 1;
		w = now();
		c = cpu_now();
		t2 = run_two(j);
		w = now() - w;
		c = cpu_now() - c;
		if (t2 == NULL) {
			fprintf(stderr, "bench control: the job failed\n");
			gb_job_free(j);
			return 1;
		}
		printf("  %5ld periods, 2 workers: wall %.2f s, CPU %.2f s (%zu tasks)\n", periods,
		       w, c, gb_job_ntasks(j));
		emax = summarize(t2);
		if (emax <= 1e-3)
			break;
	}
	if (!(emax <= 1e-3))
		printf("  max error %.2e still above 1e-3 at 8000 periods\n", emax);
	{
		gb_problem p;
		size_t len;

		w = now();
		c = cpu_now();
		if (gb_job_run(j, NULL, NULL, &t1, &len, &p) != GB_OK)
			t1 = NULL;
		w = now() - w;
		c = cpu_now() - c;
		printf("  the same job on 1 worker: wall %.2f s, CPU %.2f s; text %s the 2-worker "
		       "one's up to cost\n", w, c, t1 && before_cost(t1) == before_cost(t2) &&
		       memcmp(t1, t2, before_cost(t1)) == 0 ? "identical to" : "DIFFERS from");
	}
	free(t1);
	free(t2);
	gb_job_free(j);
	return bench_rows(quick ? 8 : 16, quick ? 500 : 1000);
}
