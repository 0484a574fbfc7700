/*
 * bench_control.c: `gimbal bench control [--quick]`, the open-loop control scan of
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
 * two show what the second worker buys on this machine. Nothing here asserts a timing.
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
#include "tests/bench/bench.h"

static double now(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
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

int gb_bench_control(int argc, char **argv)
{
	int quick = 0, a, count;
	long periods;
	char *t2 = NULL, *t1 = NULL;
	gb_job *j = NULL;
	double w, c, emax = INFINITY;

	for (a = 0; a < argc; a++)
		quick |= strcmp(argv[a], "--quick") == 0;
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
	return 0;
}
