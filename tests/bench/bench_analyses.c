/*
 * bench_analyses.c: `gimbal bench analyses`, the speed of the paper's analyses with the
 * error they reach, measured side by side in one run.
 *
 * 1. The paper-size bifurcation diagram: gamma from 2.5 to 3.1 in 601 values, 300
 *    transient and 64 sample periods, follow mode, for each of two attractors (from
 *    (1, 3, 0) and from (-2, -3, -2): at gamma 2.9 they are the rotating period-1 orbits
 *    of winding -1 and +1), the two branches on two threads, as the service runs two
 *    such jobs. Error: on every 30th value, the same branch point recomputed at
 *    rtol 1e-10 from the same start state: agreement of the period and the max
 *    section-point difference where periodic. Run side by side with dop853 at rtol 1e-7
 *    and taylor at rtol 1e-6, the tolerances at which the two reach the same error
 *    (measured: 8.7e-8 and 9.0e-8, 40/40 periods agreeing, for both; taylor at 1e-7:
 *    1.6e-8, at 1e-5: 9.1e-7), each printed with its wall and CPU time against the 10 s
 *    target; --method NAME --rtol R runs one method alone, --diagram this diagram only.
 *    The branches run with the default transient_exit (early: follow mode's early end
 *    of the transient, core/section.h), and taylor's also with "full" (every transient
 *    period), side by side in one run; each branch prints the transient periods it
 *    integrated and the values redone with the whole transient. Measured 2026-12-25 in
 *    one run (process CPU time of both branches; a machine shared with other sessions,
 *    so the wall times, 4 to 7 times the CPU, say nothing): taylor default 14.04 s,
 *    full 24.18 s; dop853 default 31.05 s; errors 8.96e-8 (taylor, both), 6.59e-8
 *    (dop853), 40/40 periods each.
 * 2. The same diagram in fixed mode (every value from (1, 3, 0)), batched against scalar
 *    side by side in one run: the default path (dop853 without hmax: groups of 8
 *    values through the batched stepper) and the scalar path (the same spec with
 *    hmax = 1000 > T, which never binds: gb_section_run per value), each job's tasks
 *    pulled by 2 threads from a shared counter as the server's workers pull them.
 *    Error of each: every 30th value recomputed by the scalar path at rtol 1e-10 from
 *    the same start: agreement of the period and, where periodic, the max section-point
 *    difference (as cycles: minimised over the cyclic shifts of the period, since a
 *    slow transient may reach the same cycle at another phase); and how many of the
 *    values have the same period on both paths.
 * 3. One Lyapunov spectrum (gamma 2.6, chaotic) to an error of 1e-3: the averaging
 *    length doubles from 100 periods until every exponent's block error is below 1e-3;
 *    the time of that last run is reported with its errors, as wall time and as the
 *    process's CPU time over the run (the job is one thread: on a shared machine the
 *    CPU time is the figure that does not depend on the other processes). The block
 *    error is an estimate from 10 blocks (about 24% noise), so the length it stops at
 *    varies with the run: 800 or 1600 periods at the default tolerance.
 * `--lyapunov` runs the spectrum alone.
 *
 * 3. Memory: the peak resident size of running and encoding one simulate job of
 *    max_points 10^6 (100 forcing periods, dop853 rtol 1e-8), each way in a child
 *    process of its own (fork; the child's ru_maxrss): the service's path (gb_job_run,
 *    the text written directly), the run alone, and (not with --quick: it takes about
 *    15 s) the former Jansson tree encoder on the same run. Target: 200 MB. Its "error":
 *    whether the two texts agree byte for byte before the cost block (wall_s differs,
 *    and so may the length of its digits), by an FNV-1a hash of each. `--memory`: this
 *    line only.
 *
 * Jobs go through the api (gb_job_parse, gb_job_run), the path the service takes.
 */
#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <sys/resource.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <jansson.h>

#include "api/api.h"
#include "api/internal.h"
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

/* Run a spec; the parsed result (caller decrefs), NULL on failure (message printed). */
static json_t *run_spec(const char *spec, double *wall)
{
	gb_problem p;
	gb_job *job = gb_job_parse(spec, strlen(spec), &p);
	char *text = NULL;
	json_t *doc = NULL;
	double t0 = now();

	memset(&p, 0, sizeof p);
	if (job == NULL) {
		fprintf(stderr, "bench: bad spec (%s): %s\n", p.pointer, p.detail);
		return NULL;
	}
	if (gb_job_run(job, NULL, NULL, &text, NULL, &p) != GB_OK)
		fprintf(stderr, "bench: job failed: %s\n", p.detail);
	else
		doc = json_loads(text, 0, NULL);
	if (wall)
		*wall = now() - t0;
	free(text);
	gb_job_free(job);
	return doc;
}

typedef struct branch {
	const char *name;      /* as printed */
	double x0[3];          /* initial state */
	int count;             /* values */
	const char *method;    /* integration method */
	const char *exit;      /* transient_exit asked for (NULL: the default) */
	double rtol;           /* tolerance */
	json_t *result;        /* the job's result */
	double wall;           /* its wall time */
} branch;

static void *branch_thread(void *arg)
{
	branch *b = arg;
	char spec[512];

	snprintf(spec, sizeof spec, "{\"kind\":\"bifurcation\",\"from\":2.5,\"to\":3.1,\"count\":%d,"
		 "\"transient_periods\":300,\"sample_periods\":64,\"mode\":\"follow\","
		 "\"initial\":[%.17g,%.17g,%.17g],\"integrator\":{\"method\":\"%s\","
		 "\"rtol\":%.17g,\"atol\":%.17g}%s%s%s}", b->count, b->x0[0], b->x0[1], b->x0[2],
		 b->method, b->rtol, b->rtol / 100, b->exit ? ",\"transient_exit\":\"" : "",
		 b->exit ? b->exit : "", b->exit ? "\"" : "");
	b->result = run_spec(spec, &b->wall);
	return NULL;
}

/*
 * The error of branch b: every 30th value recomputed at rtol 1e-10 from the start state
 * the branch had there (the last section point of the previous value).
 */
static void branch_error(const branch *b, int *agree, int *checked, double *emax)
{
	json_t *pts = json_object_get(b->result, "points"), *per = json_object_get(b->result, "period");
	json_t *vals = json_object_get(b->result, "values");
	size_t i, n = json_array_size(vals);

	*agree = *checked = 0;
	*emax = 0;
	for (i = 30; i < n; i += 30) {
		json_t *prev = json_array_get(pts, i - 1), *start;
		json_t *ref;
		char spec[512];
		double x[3];
		int k;

		/* the wrapped beta is as good a start as the unwrapped one (2 pi periodic) */
		start = json_array_get(prev, json_array_size(prev) - 1);
		for (k = 0; k < 3; k++)
			x[k] = json_number_value(json_array_get(start, (size_t)k));
		snprintf(spec, sizeof spec, "{\"kind\":\"bifurcation\",\"values\":[%.17g],"
			 "\"transient_periods\":300,\"sample_periods\":64,\"mode\":\"fixed\","
			 "\"initial\":[%.17g,%.17g,%.17g],\"integrator\":{\"method\":\"dop853\","
			 "\"rtol\":1e-10,\"atol\":1e-12}}",
			 json_number_value(json_array_get(vals, i)), x[0], x[1], x[2]);
		ref = run_spec(spec, NULL);
		if (ref == NULL)
			continue;
		(*checked)++;
		if (json_integer_value(json_array_get(per, i)) ==
		    json_integer_value(json_array_get(json_object_get(ref, "period"), 0))) {
			json_t *a = json_array_get(pts, i);
			json_t *r = json_array_get(json_object_get(ref, "points"), 0);
			size_t q;

			(*agree)++;
			for (q = 0; json_integer_value(json_array_get(per, i)) > 0 &&
				    q < json_array_size(a); q++)
				for (k = 0; k < 3; k++) {
					double d = json_number_value(json_array_get(json_array_get(a, q),
										    (size_t)k)) -
						   json_number_value(json_array_get(json_array_get(r, q),
										    (size_t)k));
					if (k == 1)
						d = remainder(d, 2 * M_PI);
					*emax = fmax(*emax, fabs(d));
				}
		}
		json_decref(ref);
	}
}

/* CPU seconds of the process (both branch threads), beside the wall time. */
static double cpu_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The diagram with one method at one tolerance: both branches, timed, then checked. */
static int bench_diagram(const char *method, double rtol, const char *exit, int json,
			 int quick)
{
	branch b[2] = {
		{ "from (1, 3, 0)", { 1, 3, 0 }, 601, method, exit, rtol, NULL, 0 },
		{ "from (-2, -3, -2)", { -2, -3, -2 }, 601, method, exit, rtol, NULL, 0 },
	};
	const char *ex = exit ? exit : "default";
	pthread_t th[2];
	double t0, c0, wall, cpu, emax_all = 0;
	int i, agree_all = 0, checked_all = 0;

	if (quick)
		b[0].count = b[1].count = 61;
	t0 = now();
	c0 = cpu_s();
	for (i = 0; i < 2; i++)
		if (pthread_create(&th[i], NULL, branch_thread, &b[i]) != 0)
			return 1;
	for (i = 0; i < 2; i++)
		pthread_join(th[i], NULL);
	wall = now() - t0;
	cpu = cpu_s() - c0;
	if (b[0].result == NULL || b[1].result == NULL)
		return 1;
	for (i = 0; i < 2; i++) {
		int agree, checked;
		double emax;
		json_t *cost = json_object_get(b[i].result, "cost");
		json_t *tu = json_object_get(b[i].result, "transient_periods_used");
		long long used = 0;
		size_t q;

		for (q = 0; q < json_array_size(tu); q++)
			used += (long long)json_integer_value(json_array_get(tu, q));

		branch_error(&b[i], &agree, &checked, &emax);
		agree_all += agree;
		checked_all += checked;
		emax_all = fmax(emax_all, emax);
		if (json)
			printf("{\"bench\":\"diagram\",\"branch\":\"%s\",\"values\":%d,"
			       "\"transient_periods\":300,\"sample_periods\":64,\"method\":\"%s\","
			       "\"transient_exit\":\"%s\",\"rtol\":%g,\"wall_s\":%.3f,\"rhs_evals\":%lld,\"steps\":%lld,"
			       "\"transient_periods_used\":%lld,\"transient_redone\":%lld,"
			       "\"period_agreement\":\"%d/%d\",\"max_point_error\":%.3e}\n",
			       b[i].name, b[i].count, method, ex, b[i].rtol, b[i].wall,
			       (long long)json_integer_value(json_object_get(cost, "rhs_evals")),
			       (long long)json_integer_value(json_object_get(cost, "steps")), used,
			       (long long)json_integer_value(json_object_get(cost,
								     "transient_redone")),
			       agree, checked, emax);
		else
			printf("diagram %-18s %d values x 364 periods, %s rtol %g, transient_exit "
			       "%s: %.2f s wall (loaded when shared), "
			       "%lld steps, %lld RHS evaluations, %lld of %d transient periods "
			       "(%lld redone); against dop853 rtol 1e-10 on %d values: period agrees "
			       "on %d, max section-point error %.2e\n",
			       b[i].name, b[i].count, method, b[i].rtol, ex, b[i].wall,
			       (long long)json_integer_value(json_object_get(cost, "steps")),
			       (long long)json_integer_value(json_object_get(cost, "rhs_evals")),
			       used, 300 * b[i].count,
			       (long long)json_integer_value(json_object_get(cost,
								     "transient_redone")),
			       checked, agree, emax);
	}
	if (json)
		printf("{\"bench\":\"diagram\",\"method\":\"%s\",\"transient_exit\":\"%s\","
		       "\"rtol\":%g,\"branches\":2,"
		       "\"threads\":2,\"values\":%d,\"wall_s\":%.3f,\"cpu_s\":%.3f,\"target_s\":10,"
		       "\"period_agreement\":\"%d/%d\",\"max_point_error\":%.3e}\n", method, ex, rtol,
		       b[0].count, wall, cpu, agree_all, checked_all, emax_all);
	else
		printf("diagram %s rtol %g, transient_exit %s: both branches on 2 threads in %.2f s "
		       "wall, loaded when shared (%.2f s CPU; target 10 s%s), period agrees on %d/%d "
		       "checked values, max section-point error %.2e\n", method, rtol, ex, wall, cpu, quick ? " for 601 values" : "",
		       agree_all, checked_all, emax_all);
	json_decref(b[0].result);
	json_decref(b[1].result);
	return 0;
}

/* Tasks of one job pulled from a shared counter by several threads. */
typedef struct pool {
	const gb_job *job;
	gb_task_result **res;
	size_t next, n;
	pthread_mutex_t mu;
	int failed;
} pool;

static void *pool_worker(void *arg)
{
	pool *pl = arg;

	for (;;) {
		gb_problem p;
		size_t i;

		pthread_mutex_lock(&pl->mu);
		i = pl->next++;
		pthread_mutex_unlock(&pl->mu);
		if (i >= pl->n)
			return NULL;
		if (gb_job_run_task(pl->job, i, NULL, NULL, &pl->res[i], &p) != GB_OK) {
			fprintf(stderr, "bench: task %zu failed: %s\n", i, p.detail);
			pl->failed = 1;
		}
	}
}

/*
 * Run a spec's tasks on two threads and reduce; the parsed result or NULL. wall: its
 * wall time; cpu (may be NULL): the process CPU time it took (both threads), the figure
 * to compare on a shared machine.
 */
static json_t *run_spec2(const char *spec, double *wall, double *cpu)
{
	gb_problem p;
	gb_job *job = gb_job_parse(spec, strlen(spec), &p);
	pool pl;
	pthread_t th[2];
	char *text = NULL;
	json_t *doc = NULL;
	double t0 = now(), c0 = cpu_now();
	size_t i, len;
	int k, started = 0;

	if (job == NULL) {
		fprintf(stderr, "bench: bad spec (%s): %s\n", p.pointer, p.detail);
		return NULL;
	}
	memset(&pl, 0, sizeof pl);
	pl.job = job;
	pl.n = gb_job_ntasks(job);
	pl.res = calloc(pl.n, sizeof *pl.res);
	pthread_mutex_init(&pl.mu, NULL);
	for (k = 0; pl.res != NULL && k < 2; k++)
		started += pthread_create(&th[k], NULL, pool_worker, &pl) == 0;
	for (k = 0; k < started; k++)
		pthread_join(th[k], NULL);
	if (pl.res != NULL && started == 2 && !pl.failed &&
	    gb_job_reduce(job, pl.res, &text, &len, &p) == GB_OK)
		doc = json_loads(text, 0, NULL);
	if (wall)
		*wall = now() - t0;
	if (cpu)
		*cpu = cpu_now() - c0;
	for (i = 0; pl.res != NULL && i < pl.n; i++)
		gb_task_result_free(pl.res[i]);
	free(pl.res);
	free(text);
	pthread_mutex_destroy(&pl.mu);
	gb_job_free(job);
	return doc;
}

/* Max distance of two samples of a period-p orbit as cycles (beta modulo 2 pi). */
static double cycle_error(const json_t *a, const json_t *b, long per)
{
	size_t n = json_array_size(a), q;
	double best = INFINITY;
	long sh;
	int k;

	for (sh = 0; sh < per; sh++) {
		double d = 0;

		for (q = 0; q + (size_t)sh < n; q++)
			for (k = 0; k < 3; k++) {
				double e = json_number_value(json_array_get(json_array_get(a, q),
									    (size_t)k)) -
					   json_number_value(json_array_get(json_array_get(b,
							q + (size_t)sh), (size_t)k));

				d = fmax(d, fabs(k == 1 ? remainder(e, 2 * M_PI) : e));
			}
		best = fmin(best, d);
	}
	return best;
}

/* Periods of r against the reference ref (values 30, 60, ... of r). */
static void fixed_error(const json_t *r, const json_t *ref, int *agree, int *checked,
			int *periodic, double *emax)
{
	json_t *per = json_object_get(r, "period"), *rper = json_object_get(ref, "period");
	size_t i, n = json_array_size(per);

	*agree = *checked = *periodic = 0;
	*emax = 0;
	for (i = 30; i < n; i += 30) {
		json_int_t pa = json_integer_value(json_array_get(per, i));
		json_int_t pr = json_integer_value(json_array_get(rper, i / 30 - 1));

		(*checked)++;
		if (pa != pr)
			continue;
		(*agree)++;
		*periodic += pa > 0;
		if (pa > 0)
			*emax = fmax(*emax, cycle_error(json_array_get(json_object_get(r, "points"), i),
							json_array_get(json_object_get(ref, "points"),
								       i / 30 - 1), (long)pa));
	}
}

static int bench_fixed(int json, int quick)
{
	const char *names[2] = { "batched", "scalar" };
	int count = quick ? 61 : 601, k, same = 0, rc = 1;
	char spec[2048], vals[1024];
	json_t *res[2] = { NULL, NULL }, *ref = NULL;
	double wall[2], cpu[2];
	size_t i, off = 0;

	/* batched first, then scalar: side by side in one run */
	for (k = 0; k < 2; k++) {
		snprintf(spec, sizeof spec, "{\"kind\":\"bifurcation\",\"from\":2.5,\"to\":3.1,"
			 "\"count\":%d,\"transient_periods\":300,\"sample_periods\":64,"
			 "\"mode\":\"fixed\",\"initial\":[1,3,0],\"integrator\":{\"method\":"
			 "\"dop853\",\"rtol\":1e-7,\"atol\":1e-9%s}}", count,
			 k == 0 ? "" : ",\"hmax\":1000");
		res[k] = run_spec2(spec, &wall[k], &cpu[k]);
		if (res[k] == NULL)
			goto done;
	}
	/* the reference: every 30th value, scalar at rtol 1e-10 */
	off += (size_t)snprintf(vals, sizeof vals, "[");
	for (i = 30; i < (size_t)count; i += 30)
		off += (size_t)snprintf(vals + off, sizeof vals - off, "%s%.17g", i > 30 ? "," : "",
					json_number_value(json_array_get(
						json_object_get(res[0], "values"), i)));
	snprintf(vals + off, sizeof vals - off, "]");
	snprintf(spec, sizeof spec, "{\"kind\":\"bifurcation\",\"values\":%s,"
		 "\"transient_periods\":300,\"sample_periods\":64,\"mode\":\"fixed\","
		 "\"initial\":[1,3,0],\"integrator\":{\"method\":\"dop853\",\"rtol\":1e-10,"
		 "\"atol\":1e-12,\"hmax\":1000}}", vals);
	ref = run_spec2(spec, NULL, NULL);
	if (ref == NULL)
		goto done;
	for (i = 0; i < (size_t)count; i++)
		same += json_integer_value(json_array_get(json_object_get(res[0], "period"), i)) ==
			json_integer_value(json_array_get(json_object_get(res[1], "period"), i));
	for (k = 0; k < 2; k++) {
		int agree, checked, periodic;
		double emax;
		json_t *cost = json_object_get(res[k], "cost");
		const char *b = json_string_value(json_object_get(json_object_get(res[k],
							"accuracy"), "batched"));

		fixed_error(res[k], ref, &agree, &checked, &periodic, &emax);
		if (json)
			printf("{\"bench\":\"diagram_fixed\",\"stepper\":\"%s\",\"batched\":%s%s%s,"
			       "\"values\":%d,\"transient_periods\":300,\"sample_periods\":64,"
			       "\"method\":\"dop853\",\"rtol\":1e-7,\"threads\":2,\"tasks\":%lld,"
			       "\"wall_s\":%.3f,\"cpu_s\":%.3f,\"rhs_evals\":%lld,"
			       "\"period_agreement\":\"%d/%d\",\"periodic_checked\":%d,"
			       "\"max_point_error\":%.3e,\"target_s\":10}\n", names[k],
			       b ? "\"" : "", b ? b : "null", b ? "\"" : "", count,
			       (long long)json_integer_value(json_object_get(cost, "tasks")), wall[k],
			       cpu[k],
			       (long long)json_integer_value(json_object_get(cost, "rhs_evals")),
			       agree, checked, periodic, emax);
		else
			printf("diagram fixed %-8s %d values x 364 periods, dop853 rtol 1e-7, %lld "
			       "tasks on 2 threads: %.2f s (%.2f s CPU), %lld RHS evaluations; against rtol 1e-10 "
			       "on %d values: period agrees on %d, max section-point error %.2e over the %d "
			       "periodic ones%s%s\n",
			       names[k], count,
			       (long long)json_integer_value(json_object_get(cost, "tasks")), wall[k],
			       cpu[k],
			       (long long)json_integer_value(json_object_get(cost, "rhs_evals")),
			       checked, agree, emax, periodic, b ? "; " : "", b ? b : "");
	}
	if (json)
		printf("{\"bench\":\"diagram_fixed\",\"speedup_wall\":%.3f,\"speedup_cpu\":%.3f,"
		       "\"periods_equal\":\"%d/%d\"}\n", wall[1] / wall[0], cpu[1] / cpu[0], same,
		       count);
	else
		printf("diagram fixed: batched %.2fx faster than scalar (wall; %.2fx in CPU time); "
		       "the same period at %d of %d values\n", wall[1] / wall[0], cpu[1] / cpu[0],
		       same, count);
	rc = 0;
done:
	json_decref(res[0]);
	json_decref(res[1]);
	json_decref(ref);
	return rc;
}

static int bench_lyapunov(int json)
{
	long periods;

	for (periods = 100; periods <= 6400; periods *= 2) {
		char spec[256];
		double wall, emax = 0, cpu = cpu_now();
		json_t *r, *err;
		int k;

		snprintf(spec, sizeof spec, "{\"kind\":\"lyapunov\",\"model\":{\"gamma\":2.6},"
			 "\"transient_periods\":100,\"periods\":%ld}", periods);
		r = run_spec(spec, &wall);
		cpu = cpu_now() - cpu;
		if (r == NULL)
			return 1;
		err = json_object_get(r, "error");
		for (k = 0; k < 3; k++)
			emax = fmax(emax, json_number_value(json_array_get(err, (size_t)k)));
		if (emax <= 1e-3 || periods == 6400) {
			json_t *ex = json_object_get(r, "exponents");

			if (json)
				printf("{\"bench\":\"lyapunov\",\"gamma\":2.6,\"periods\":%ld,"
				       "\"wall_s\":%.3f,\"cpu_s\":%.3f,\"max_error\":%.3e,"
				       "\"exponents\":[%.6f,%.6f,%.6f],\"target_s\":0.5}\n", periods,
				       wall, cpu, emax,
				       json_number_value(json_array_get(ex, 0)),
				       json_number_value(json_array_get(ex, 1)),
				       json_number_value(json_array_get(ex, 2)));
			else
				printf("lyapunov spectrum at gamma 2.6: %ld periods (+100 transient), "
				       "%.3f s (CPU %.3f s), largest error %.2e (target 1e-3 in 0.5 s); "
				       "exponents %.5f %.5f %.5f\n", periods, wall, cpu, emax,
				       json_number_value(json_array_get(ex, 0)),
				       json_number_value(json_array_get(ex, 1)),
				       json_number_value(json_array_get(ex, 2)));
			json_decref(r);
			return 0;
		}
		json_decref(r);
	}
	return 0;
}

/* What a memory child does. */
enum { MEM_STREAM, MEM_RUN, MEM_TREE };

/* What a memory child reports through its pipe. */
typedef struct mem_report {
	int ok;                /* 1: the job ran (and encoded) */
	size_t bytes;          /* result text length */
	uint64_t hash;         /* FNV-1a of the text before "cost": */
	double wall;           /* seconds, in the child */
	double peak_mb;        /* the child's peak resident size (ru_maxrss) */
} mem_report;

static uint64_t fnv1a(const char *s, size_t n)
{
	uint64_t h = 1469598103934665603ull;
	size_t i;

	for (i = 0; i < n; i++)
		h = (h ^ (unsigned char)s[i]) * 1099511628211ull;
	return h;
}

/* The child's work: the service's path, the run alone, or the run and the tree. */
static void mem_child_work(int mode, const char *spec, mem_report *r)
{
	json_t *root = NULL, *doc = NULL;
	gb_simulate_result res;
	gb_simulate_job sj;
	gb_problem p;
	gb_error err;
	gb_job *job;
	char *text = NULL, *cut;
	double t0 = now();
	struct rusage ru;

	memset(&res, 0, sizeof res);
	memset(&sj, 0, sizeof sj);
	if (mode == MEM_STREAM) {
		job = gb_job_parse(spec, strlen(spec), &p);
		r->ok = job != NULL && gb_job_run(job, NULL, NULL, &text, &r->bytes, &p) == GB_OK;
		gb_job_free(job);
	} else {
		root = json_loads(spec, JSON_DECODE_INT_AS_REAL, NULL);
		r->ok = root != NULL && gb_simulate_job_parse(root, &sj, &p) == 0 &&
			gb_simulate_run(&sj.spec, NULL, NULL, &res, &err) == GB_OK;
		if (r->ok && mode == MEM_TREE)
			r->ok = gb_simulate_result_encode(&sj, &res, &doc, &p) == GB_OK &&
				gb_enc_dump(doc, &text, &r->bytes, &p) == GB_OK;
		json_decref(doc);
		gb_simulate_result_clear(&res);
		json_decref(root);
	}
	r->wall = now() - t0;
	if (text != NULL) {
		cut = strstr(text, "\"cost\":");
		r->hash = fnv1a(text, cut ? (size_t)(cut - text) : r->bytes);
	}
	free(text);
	if (getrusage(RUSAGE_SELF, &ru) == 0)
		r->peak_mb = (double)ru.ru_maxrss / 1024.0;  /* KiB on Linux */
}

/* Run mode in a child; its report and peak resident size (MB), 0 on failure. */
static int mem_child(int mode, const char *spec, mem_report *r, double *peak_mb)
{
	int fd[2], status = 0;
	pid_t pid;

	memset(r, 0, sizeof *r);
	if (pipe(fd) != 0)
		return 0;
	fflush(stdout);
	pid = fork();
	if (pid < 0) {
		close(fd[0]);
		close(fd[1]);
		return 0;
	}
	if (pid == 0) {
		close(fd[0]);
		mem_child_work(mode, spec, r);
		if (write(fd[1], r, sizeof *r) != (ssize_t)sizeof *r)
			_exit(1);
		_exit(0);
	}
	close(fd[1]);
	if (read(fd[0], r, sizeof *r) != (ssize_t)sizeof *r)
		r->ok = 0;
	close(fd[0]);
	if (waitpid(pid, &status, 0) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
		return 0;
	*peak_mb = r->peak_mb;
	return r->ok;
}

static int bench_memory(int json, int quick)
{
	double T = 2 * M_PI / 0.12, peak = 0, peak_run = 0, peak_tree = 0;
	mem_report st, run, tree;
	char spec[512];
	int ok_tree = 0;

	snprintf(spec, sizeof spec, "{\"kind\":\"simulate\",\"model\":{\"gamma\":2.7},"
		 "\"initial\":[1,3,0],\"t_end\":%.17g,\"integrator\":{\"method\":"
		 "\"dop853\",\"rtol\":1e-8,\"atol\":1e-10},\"output\":{\"max_points\":%d}}",
		 100 * T, GB_SIMULATE_MAX_POINTS_LIMIT);
	if (!mem_child(MEM_STREAM, spec, &st, &peak) || !mem_child(MEM_RUN, spec, &run, &peak_run)) {
		fprintf(stderr, "bench: the memory job failed\n");
		return 1;
	}
	if (!quick)
		ok_tree = mem_child(MEM_TREE, spec, &tree, &peak_tree);
	if (json) {
		printf("{\"bench\":\"memory\",\"kind\":\"simulate\",\"max_points\":%d,"
		       "\"spec\":%s,\"result_bytes\":%zu,\"peak_rss_mb\":%.1f,\"target_mb\":200,"
		       "\"wall_s\":%.3f,\"run_only_peak_rss_mb\":%.1f,\"run_only_wall_s\":%.3f,",
		       GB_SIMULATE_MAX_POINTS_LIMIT, spec, st.bytes, peak, st.wall, peak_run,
		       run.wall);
		if (ok_tree)
			printf("\"tree_peak_rss_mb\":%.1f,\"tree_wall_s\":%.3f,\"tree_result_bytes\":%zu,"
			       "\"same_text_as_tree\":%s}\n", peak_tree, tree.wall, tree.bytes,
			       tree.hash == st.hash ? "true" : "false");
		else
			printf("\"tree_peak_rss_mb\":null,\"tree_wall_s\":null,"
			       "\"tree_result_bytes\":null,\"same_text_as_tree\":null}\n");
	} else {
		printf("memory: simulate of %d points (%zu bytes of result): peak resident "
		       "%.1f MB in %.2f s (target 200 MB); the run alone %.1f MB\n",
		       GB_SIMULATE_MAX_POINTS_LIMIT, st.bytes, peak, st.wall, peak_run);
		if (ok_tree)
			printf("memory: the former tree encoder on the same run: %.1f MB in "
			       "%.2f s; texts %s before the cost block\n", peak_tree, tree.wall,
			       tree.hash == st.hash ? "identical"
									   : "DIFFER");
		printf("memory: spec %s\n", spec);
	}
	return 0;
}

/*
 * The methods the diagram runs, side by side: dop853 at rtol 1e-7 (the figure before
 * taylor ran in section runs) and taylor at the rtol whose error matches it (measured
 * with --method taylor --rtol R, see the top of this file).
 */
#define DIAGRAM_TAYLOR_RTOL 1e-6

int gb_bench_analyses(int argc, char **argv)
{
	int json = 0, quick = 0, memory = 0, only_lya = 0, a, rc = 0, only_diagram = 0;
	const char *method = NULL;
	double rtol = 0;
	for (a = 0; a < argc; a++) {
		if (strcmp(argv[a], "--json") == 0) {
			json = 1;
		} else if (strcmp(argv[a], "--quick") == 0) {
			quick = 1;
		} else if (strcmp(argv[a], "--memory") == 0) {
			memory = 1;
		} else if (strcmp(argv[a], "--lyapunov") == 0) {
			only_lya = 1;
		} else if (strcmp(argv[a], "--diagram") == 0) {
			only_diagram = 1;
		} else if (strcmp(argv[a], "--method") == 0 && a + 1 < argc) {
			method = argv[++a];
		} else if (strcmp(argv[a], "--rtol") == 0 && a + 1 < argc) {
			rtol = atof(argv[++a]);
		} else {
			fprintf(stderr, "gimbal bench analyses: unknown option '%s' (options: --json, "
				"--quick, --memory, --lyapunov, --diagram, --method NAME --rtol R)\n",
				argv[a]);
			return 2;
		}
	}
	/* First, while this process is small: a forked child counts the pages it shares. */
	if (!only_lya && !only_diagram)
		rc = bench_memory(json, quick);
	if (rc == 0 && !memory && !only_lya && method != NULL) {
		rc = bench_diagram(method, rtol > 0 ? rtol : 1e-7, NULL, json, quick);
		if (rc == 0)
			rc = bench_diagram(method, rtol > 0 ? rtol : 1e-7, "full", json, quick);
	} else if (rc == 0 && !memory && !only_lya) {
		rc = bench_diagram("dop853", 1e-7, NULL, json, quick);
		if (rc == 0)
			rc = bench_diagram("taylor", DIAGRAM_TAYLOR_RTOL, NULL, json, quick);
		if (rc == 0)
			rc = bench_diagram("taylor", DIAGRAM_TAYLOR_RTOL, "full", json, quick);
	}
	if (rc == 0 && !memory && !only_diagram && !only_lya)
		rc = bench_fixed(json, quick);
	if (rc == 0 && !memory && !only_diagram)
		rc = bench_lyapunov(json);
	return rc;
}
