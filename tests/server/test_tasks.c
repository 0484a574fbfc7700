/*
 * test_tasks.c: the task scheduler (server/tasks.h) with fake tasks, driven the way the
 * daemon's workers drive it: threads sleep in a gb_queue (gb_queue_pop_or with
 * gb_tasks_ready), a thread that pops an id publishes that job's tasks, and every
 * thread runs the scheduler's work before it pops again.
 *
 * A fake task sleeps in 1 ms steps, reporting its fraction at every step and stopping
 * when told to (as core does through its progress callback); its result is a malloc'd
 * number that names the job and the task, so the finish callback can check that the
 * results come in task order. Failures carry a malloc'd message. Run under ASan, the
 * test also shows that every result and error is freed exactly once.
 *
 * Checks: results in order (one job, many tasks, several threads); many jobs at once;
 * oldest job first (one thread: all of job A's tasks before any of B's); a failing task
 * fails the job with its error, drops the pending tasks and stops the running ones;
 * stop (DELETE) ends a job whose tasks run for seconds within 100 ms; stop of a job
 * with nothing running, stop_all, and jobs born stopped; progress = (done + running
 * fractions) / n, or the largest report for shared progress (never back); a job whose
 * tasks all succeed is done even when a stop came late; the counters.
 */
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "server/queue.h"
#include "server/tasks.h"
#include "tests/test.h"

#define MAX_THREADS 8
#define MAX_JOBS 16
#define MAX_LOG 4096

typedef struct fake_job {
	int tag;                 /* job number: results are tag * 100000 + i */
	char key[GB_ID_LEN + 1]; /* its id in the queue and the scheduler */
	size_t n;                /* tasks */
	int ms;                  /* each task's length in ms (1 ms steps) */
	int ms_spread;           /* plus (i * 7) % (ms_spread + 1) ms */
	long fail_at;            /* task that fails at once, -1: none */
	int deaf;                /* tasks never call progress (ignore stops) */
	int shared;              /* shared_progress: tasks report the job's fraction */
	atomic_int *gate;        /* when set: tasks report 0.5, wait until *gate != 0 */
	int items;               /* tasks log {"i":i} and stage "sweep" at i first */
	atomic_int started;      /* tasks started */
	atomic_int stopped;      /* tasks that stopped because progress said so */
	pthread_mutex_t mu;      /* guards the fields below */
	pthread_cond_t cv;       /* signalled by finish */
	int finished;            /* finish calls */
	int in_order;            /* DONE: every outs[i] is this job's task i */
	gb_tasks_outcome o;      /* what finish was told (pointers not kept) */
	char err[64];            /* FAILED: the error text */
	double t_finish;         /* when finish was called */
} fake_job;

/* Task starts of every job, in order, as tag * 1000 + i. */
static pthread_mutex_t log_mu = PTHREAD_MUTEX_INITIALIZER;
static int start_log[MAX_LOG];
static int start_count;
static atomic_int wakes;

static double now_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void sleep_ms(int ms)
{
	struct timespec ts = { ms / 1000, (long)(ms % 1000) * 1000000L };

	nanosleep(&ts, NULL);
}

static void fake_init(fake_job *j, int tag, size_t n, int ms)
{
	memset(j, 0, sizeof *j);
	j->tag = tag;
	snprintf(j->key, sizeof j->key, "%064d", tag);
	j->n = n;
	j->ms = ms;
	j->fail_at = -1;
	atomic_init(&j->started, 0);
	atomic_init(&j->stopped, 0);
	pthread_mutex_init(&j->mu, NULL);
	pthread_cond_init(&j->cv, NULL);
}

static void fake_clear(fake_job *j)
{
	pthread_cond_destroy(&j->cv);
	pthread_mutex_destroy(&j->mu);
}

static int fake_run(void *ctx, void *worker, size_t i, gb_tasks_progress_fn progress,
		    void *pctx, void **out, void **err)
{
	fake_job *j = ctx;
	int ms = j->ms + (j->ms_spread ? (int)(i * 7) % (j->ms_spread + 1) : 0), k;
	int *r;

	atomic_fetch_add(&j->started, 1);
	pthread_mutex_lock(&log_mu);
	if (start_count < MAX_LOG)
		start_log[start_count++] = j->tag * 1000 + (int)i;
	pthread_mutex_unlock(&log_mu);
	if ((long)i == j->fail_at) {
		*err = malloc(64);
		if (*err != NULL)
			snprintf(*err, 64, "task %zu failed", i);
		return 1;
	}
	if (j->items) {
		char item[32];

		snprintf(item, sizeof item, "{\"i\":%zu}", i);
		gb_tasks_item(pctx, item, strlen(item));
		gb_tasks_stage(pctx, "sweep", "gamma", (double)i);
	}
	while (j->gate != NULL && atomic_load(j->gate) == 0) {
		if (progress(0.5, pctx)) {
			atomic_fetch_add(&j->stopped, 1);
			return 2;
		}
		sleep_ms(1);
	}
	for (k = 0; k < ms; k++) {
		if (!j->deaf && progress((double)k / ms, pctx)) {
			atomic_fetch_add(&j->stopped, 1);
			*err = malloc(64);
			if (*err != NULL)
				snprintf(*err, 64, "task %zu stopped", i);
			return 2;
		}
		sleep_ms(1);
	}
	r = malloc(sizeof *r);
	if (r == NULL)
		return 3;
	*r = j->tag * 100000 + (int)i;
	*out = r;
	return 0;
}

static void fake_finish(void *ctx, void *worker, const gb_tasks_outcome *o)
{
	fake_job *j = ctx;
	size_t i;

	pthread_mutex_lock(&j->mu);
	j->finished++;
	j->o = *o;
	j->o.outs = NULL;
	j->o.err = NULL;
	j->t_finish = now_s();
	j->in_order = o->end == GB_TASKS_DONE;
	for (i = 0; i < o->n && j->in_order; i++)
		j->in_order = o->outs[i] != NULL &&
			      *(const int *)o->outs[i] == j->tag * 100000 + (int)i;
	if (o->end == GB_TASKS_FAILED && o->err != NULL)
		snprintf(j->err, sizeof j->err, "%s", (const char *)o->err);
	pthread_cond_broadcast(&j->cv);
	pthread_mutex_unlock(&j->mu);
}

static int fake_shared(void *ctx)
{
	return ((const fake_job *)ctx)->shared;
}

static const gb_tasks_ops fake_ops = { fake_run, free, free, fake_finish, fake_shared };

/* Wait (at most timeout seconds) for finish; 1 when it came. */
static int fake_wait(fake_job *j, double timeout)
{
	double until = now_s() + timeout;
	int done;

	pthread_mutex_lock(&j->mu);
	while (j->finished == 0 && now_s() < until) {
		pthread_mutex_unlock(&j->mu);
		sleep_ms(1);
		pthread_mutex_lock(&j->mu);
	}
	done = j->finished;
	pthread_mutex_unlock(&j->mu);
	return done;
}

/* ---- a pool of threads like the daemon's ---------------------------------------- */

typedef struct pool {
	gb_queue *q;                 /* ids of jobs to claim */
	gb_tasks *t;                 /* the scheduler */
	fake_job *jobs[MAX_JOBS];    /* by tag */
	pthread_t th[MAX_THREADS];   /* the workers */
	int n;                       /* started */
} pool;

static void pool_wake(void *q)
{
	atomic_fetch_add(&wakes, 1);
	gb_queue_wake(q);
}

static void *pool_main(void *arg)
{
	pool *p = arg;
	char id[GB_ID_LEN + 1];
	int rc, tag;

	while ((rc = gb_queue_pop_or(p->q, id, gb_tasks_ready, p->t)) >= 0) {
		if (rc == 1) {
			gb_tasks_run_one(p->t, p);
			continue;
		}
		tag = atoi(id);
		if (tag >= 0 && tag < MAX_JOBS && p->jobs[tag] != NULL)
			GB_CHECK(gb_tasks_add(p->t, id, p->jobs[tag]->n, &fake_ops,
					      p->jobs[tag]) == 0, "publish job %d", tag);
	}
	return NULL;
}

static void pool_start(pool *p, int threads)
{
	int i;

	memset(p, 0, sizeof *p);
	p->q = gb_queue_new(100);
	p->t = gb_tasks_new(pool_wake, p->q);
	for (i = 0; i < threads; i++)
		if (pthread_create(&p->th[p->n], NULL, pool_main, p) == 0)
			p->n++;
	GB_CHECK(p->n == threads, "started %d of %d threads", p->n, threads);
}

static void pool_submit(pool *p, fake_job *j)
{
	p->jobs[j->tag] = j;
	GB_CHECK(gb_queue_push(p->q, j->key, 1) == 0, "push job %d", j->tag);
}

static void pool_stop(pool *p)
{
	int i;

	gb_queue_close(p->q);
	for (i = 0; i < p->n; i++)
		pthread_join(p->th[i], NULL);
	gb_tasks_free(p->t);
	gb_queue_free(p->q);
}

/* ---- the checks ------------------------------------------------------------------ */

static void test_results_in_order(void)
{
	fake_job j;
	pool p;

	fake_init(&j, 1, 64, 0);
	j.ms_spread = 3;   /* 0..3 ms: tasks end out of order */
	pool_start(&p, 4);
	pool_submit(&p, &j);
	GB_CHECK(fake_wait(&j, 10), "64 tasks on 4 threads finish");
	GB_CHECK(j.finished == 1, "finish called once, not %d", j.finished);
	GB_CHECK(j.o.end == GB_TASKS_DONE, "job done (end %d)", (int)j.o.end);
	GB_CHECK(j.o.done == 64 && j.o.n == 64, "64 of 64 done, not %zu of %zu", j.o.done,
		 j.o.n);
	GB_CHECK(j.in_order, "results handed to finish in task order");
	GB_CHECK_ABS(j.o.progress, 1.0, 0, "progress of a done job");
	GB_CHECK(atomic_load(&j.started) == 64, "each task ran once (%d)",
		 atomic_load(&j.started));
	pool_stop(&p);
	fake_clear(&j);
}

static void test_many_jobs(void)
{
	fake_job j[12];
	unsigned long completed = 0;
	size_t running = 1, total = 0;
	int i;
	pool p;

	pool_start(&p, 3);
	for (i = 0; i < 12; i++) {
		fake_init(&j[i], i, (size_t)(1 + (i * 5) % 20), 1);
		j[i].ms_spread = 2;
		total += j[i].n;
		pool_submit(&p, &j[i]);
	}
	for (i = 0; i < 12; i++) {
		GB_CHECK(fake_wait(&j[i], 10), "job %d finishes", i);
		GB_CHECK(j[i].finished == 1 && j[i].o.end == GB_TASKS_DONE && j[i].in_order,
			 "job %d: done once with its results in order", i);
	}
	gb_tasks_counts(p.t, &running, &completed);
	GB_CHECK(running == 0, "no task running at the end (%zu)", running);
	GB_CHECK(completed == total, "tasks completed %lu, expected %zu", completed, total);
	pool_stop(&p);
	for (i = 0; i < 12; i++)
		fake_clear(&j[i]);
}

static void test_oldest_first(void)
{
	fake_job a, b;
	int i, ok = 1;
	pool p;

	start_count = 0;
	fake_init(&a, 2, 5, 2);
	fake_init(&b, 3, 5, 2);
	pool_start(&p, 1);
	pool_submit(&p, &a);
	pool_submit(&p, &b);
	GB_CHECK(fake_wait(&a, 10) && fake_wait(&b, 10), "both jobs finish");
	pool_stop(&p);
	GB_CHECK(start_count == 10, "10 task starts logged, not %d", start_count);
	for (i = 0; i < 10 && i < start_count; i++)
		ok = ok && start_log[i] == (i < 5 ? 2000 + i : 3000 + i - 5);
	GB_CHECK(ok, "one thread runs all of job A's tasks before it claims job B");
	fake_clear(&a);
	fake_clear(&b);
}

static void test_failure(void)
{
	fake_job j;
	int started;
	double t0;
	pool p;

	fake_init(&j, 4, 40, 3000);
	j.fail_at = 1;   /* the others would run 3 s each */
	t0 = now_s();
	pool_start(&p, 3);
	pool_submit(&p, &j);
	GB_CHECK(fake_wait(&j, 10), "failed job settles");
	started = atomic_load(&j.started);
	printf("failure: job settled %.1f ms after it was submitted; %d tasks started\n",
	       1e3 * (j.t_finish - t0), started);
	GB_CHECK(j.o.end == GB_TASKS_FAILED, "job failed (end %d)", (int)j.o.end);
	GB_CHECK(j.o.failed == 1, "the failure is task 1's, not %zu's", j.o.failed);
	GB_CHECK(strcmp(j.err, "task 1 failed") == 0, "its error is task 1's: '%s'", j.err);
	GB_CHECK(started >= 2 && started <= 3, "pending tasks dropped: %d started", started);
	GB_CHECK(atomic_load(&j.stopped) == started - 1, "the running tasks were stopped "
		 "(%d of %d)", atomic_load(&j.stopped), started - 1);
	GB_CHECK(j.t_finish - t0 < 1.0, "settled well before a 3 s task could end");
	pool_stop(&p);
	fake_clear(&j);
}

static void test_cancel(void)
{
	unsigned long completed = 0;
	size_t running = 0;
	fake_job j;
	double t0, until;
	pool p;

	fake_init(&j, 5, 100, 2000);
	pool_start(&p, 2);
	pool_submit(&p, &j);
	until = now_s() + 5;
	while (running < 2 && now_s() < until) {
		sleep_ms(1);
		gb_tasks_counts(p.t, &running, &completed);
	}
	GB_CHECK(running == 2, "two tasks running before the stop (%zu)", running);
	sleep_ms(20);
	t0 = now_s();
	GB_CHECK(gb_tasks_stop(p.t, j.key, 4), "the job is found by its key");
	GB_CHECK(fake_wait(&j, 5), "cancelled job settles");
	printf("cancel: job of 2 s tasks settled %.1f ms after the stop\n",
	       1e3 * (j.t_finish - t0));
	GB_CHECK(j.t_finish - t0 < 0.1, "settled within 100 ms of the stop (%.1f ms)",
		 1e3 * (j.t_finish - t0));
	GB_CHECK(j.o.end == GB_TASKS_STOPPED && j.o.stop == 4, "stopped with its flags "
		 "(end %d, stop %u)", (int)j.o.end, j.o.stop);
	GB_CHECK(j.o.done == 0 && atomic_load(&j.started) == 2, "pending tasks dropped "
		 "(%d started)", atomic_load(&j.started));
	GB_CHECK(j.o.progress > 0 && j.o.progress < 0.02, "progress reached is kept: %g",
		 j.o.progress);
	GB_CHECK(!gb_tasks_stop(p.t, j.key, 4), "a settled job is no longer found");
	pool_stop(&p);
	fake_clear(&j);
}

static void test_stop_idle_and_stop_all(void)
{
	gb_queue *q = gb_queue_new(1);
	gb_tasks *t = gb_tasks_new(pool_wake, q);
	double p = -1;
	fake_job a, b;
	int w;

	/* With no thread at all, the test is the worker. */
	fake_init(&a, 6, 10, 1);
	fake_init(&b, 7, 10, 1);
	GB_CHECK(gb_tasks_add(t, a.key, 0, &fake_ops, &a) == -1, "a job of 0 tasks is refused");
	GB_CHECK(!gb_tasks_ready(t), "nothing to do in an empty scheduler");
	GB_CHECK(gb_tasks_run_one(t, NULL) == 0, "run_one with nothing to do returns 0");
	w = atomic_load(&wakes);
	GB_CHECK(gb_tasks_add(t, a.key, a.n, &fake_ops, &a) == 0, "publish");
	GB_CHECK(atomic_load(&wakes) > w, "publishing wakes the workers");
	GB_CHECK(gb_tasks_ready(t), "a published job is work");
	GB_CHECK(gb_tasks_progress(t, a.key, &p) && p == 0, "progress 0 before any task");
	GB_CHECK(!gb_tasks_progress(t, b.key, &p), "an unknown key has no progress");
	w = atomic_load(&wakes);
	GB_CHECK(gb_tasks_stop(t, a.key, 1), "stop it before any task ran");
	GB_CHECK(atomic_load(&wakes) > w, "a stopped job with nothing running wakes a worker");
	GB_CHECK(gb_tasks_ready(t), "settling it is work for a worker");
	GB_CHECK(gb_tasks_run_one(t, NULL) == 1 && a.finished == 1, "run_one settles it");
	GB_CHECK(a.o.end == GB_TASKS_STOPPED && a.o.stop == 1 && atomic_load(&a.started) == 0,
		 "stopped, no task ran");
	GB_CHECK(!gb_tasks_ready(t), "nothing left");

	gb_tasks_stop_all(t, 2);
	GB_CHECK(gb_tasks_add(t, b.key, b.n, &fake_ops, &b) == 0, "publish after stop_all");
	GB_CHECK(gb_tasks_run_one(t, NULL) == 1 && b.finished == 1, "born stopped, settled");
	GB_CHECK(b.o.end == GB_TASKS_STOPPED && b.o.stop == 2 && atomic_load(&b.started) == 0,
		 "a job published after stop_all runs no task (stop %u)", b.o.stop);
	gb_tasks_free(t);
	gb_queue_free(q);
	fake_clear(&a);
	fake_clear(&b);
}

static void test_stop_all_running(void)
{
	fake_job j;
	double t0;
	pool p;

	fake_init(&j, 8, 10, 2000);
	pool_start(&p, 2);
	pool_submit(&p, &j);
	while (atomic_load(&j.started) < 2)
		sleep_ms(1);
	t0 = now_s();
	gb_tasks_stop_all(p.t, 2);
	GB_CHECK(fake_wait(&j, 5), "stop_all settles a running job");
	GB_CHECK(j.o.end == GB_TASKS_STOPPED && j.o.stop == 2, "stopped by stop_all");
	GB_CHECK(j.t_finish - t0 < 0.1, "within 100 ms (%.1f ms)", 1e3 * (j.t_finish - t0));
	pool_stop(&p);
	fake_clear(&j);
}

static void test_progress(void)
{
	atomic_int gate;
	double p = -1, until;
	size_t running = 0;
	fake_job j;
	pool pl;

	atomic_init(&gate, 0);
	fake_init(&j, 9, 4, 1);
	j.gate = &gate;
	pool_start(&pl, 2);
	pool_submit(&pl, &j);
	/* Two tasks at 0.5 each, none done: (0 + 0.5 + 0.5) / 4. */
	until = now_s() + 5;
	while (now_s() < until && !(gb_tasks_progress(pl.t, j.key, &p) && p == 0.25))
		sleep_ms(1);
	GB_CHECK_ABS(p, 0.25, 0, "progress = (done + running fractions) / n");
	gb_tasks_counts(pl.t, &running, NULL);
	GB_CHECK(running == 2, "gauge: 2 tasks running (%zu)", running);
	atomic_store(&gate, 1);
	GB_CHECK(fake_wait(&j, 5), "job finishes once the gate opens");
	GB_CHECK(j.o.end == GB_TASKS_DONE && j.in_order, "done, in order");
	pool_stop(&pl);
	fake_clear(&j);
}

/*
 * A job whose tasks report the whole job's fraction (shared_progress, a basin crew): on one
 * worker the first task's 0.5 is the job's 0.5 (the mean would say 0.125), and when the
 * gate opens and the task starts again from 0 (k / ms) the job's progress stays at 0.5
 * or more, never less than any earlier sample, until it settles.
 */
static void test_shared_progress(void)
{
	atomic_int gate;
	double p = -1, last = 0, until;
	int back = 0, samples = 0;
	fake_job j;
	pool pl;

	atomic_init(&gate, 0);
	fake_init(&j, 11, 4, 20);
	j.gate = &gate;
	j.shared = 1;
	pool_start(&pl, 1);
	pool_submit(&pl, &j);
	until = now_s() + 5;
	while (now_s() < until && !(gb_tasks_progress(pl.t, j.key, &p) && p == 0.5))
		sleep_ms(1);
	GB_CHECK_ABS(p, 0.5, 0, "shared progress: the task's report is the job's, not / n");
	last = p;
	atomic_store(&gate, 1);
	until = now_s() + 5;
	while (now_s() < until) {
		int settled;

		pthread_mutex_lock(&j.mu);
		settled = j.finished;
		pthread_mutex_unlock(&j.mu);
		if (settled || !gb_tasks_progress(pl.t, j.key, &p))
			break;
		back += p < last;
		last = p;
		samples++;
		sleep_ms(1);
	}
	GB_CHECK(samples > 5 && back == 0, "shared progress never goes back (%d of %d "
		 "samples lower than the one before)", back, samples);
	GB_CHECK(fake_wait(&j, 5), "the job finishes");
	GB_CHECK(j.o.end == GB_TASKS_DONE && j.o.progress == 1, "done at progress 1 (%g)",
		 j.o.progress);
	pool_stop(&pl);
	fake_clear(&j);
}

static void test_done_despite_late_stop(void)
{
	fake_job j;
	pool p;

	fake_init(&j, 10, 1, 60);
	j.deaf = 1;   /* never asks: like a task past its last progress report */
	pool_start(&p, 1);
	pool_submit(&p, &j);
	while (atomic_load(&j.started) < 1)
		sleep_ms(1);
	GB_CHECK(gb_tasks_stop(p.t, j.key, 1), "stop while the task runs");
	GB_CHECK(fake_wait(&j, 5), "the job settles");
	GB_CHECK(j.o.end == GB_TASKS_DONE && j.o.stop == 1 && j.in_order,
		 "all tasks succeeded: done, with the stop flags noted (end %d)", (int)j.o.end);
	pool_stop(&p);
	fake_clear(&j);
}

/*
 * The partial log: two tasks of four held at a gate on two workers have logged one item
 * each ({"i":0} and {"i":1}, in whichever order they ran); from = 1 gives the second
 * alone, from past the end none; the stage is the last one reported; after the job
 * settles it has no log (0).
 */
static void test_partial_log(void)
{
	char *text = NULL;
	size_t len = 0, count = 0;
	gb_tasks_note note;
	atomic_int gate;
	int trunc = 1, got = 0;
	double until;
	fake_job j;
	pool pl;

	atomic_init(&gate, 0);
	fake_init(&j, 12, 4, 1);
	j.gate = &gate;
	j.items = 1;
	pool_start(&pl, 2);
	pool_submit(&pl, &j);
	until = now_s() + 5;
	while (now_s() < until) {
		got = gb_tasks_partial(pl.t, j.key, 0, &text, &len, &count, &trunc, &note);
		if (got == 1 && count == 2)
			break;
		if (got == 1)
			free(text);
		text = NULL;
		sleep_ms(1);
	}
	GB_CHECK(got == 1 && count == 2 && text != NULL, "two items logged (%d, %zu)", got,
		 count);
	if (text != NULL) {
		GB_CHECK(strcmp(text, "{\"i\":0},{\"i\":1}") == 0 ||
			 strcmp(text, "{\"i\":1},{\"i\":0}") == 0, "items joined: %s", text);
		GB_CHECK(len == strlen(text) && !trunc, "length %zu, not truncated", len);
		GB_CHECK(strcmp(note.stage, "sweep") == 0 && strcmp(note.param, "gamma") == 0 &&
			 (note.value == 0 || note.value == 1), "stage %s %s %g", note.stage,
			 note.param, note.value);
		free(text);
	}
	text = NULL;
	GB_CHECK(gb_tasks_partial(pl.t, j.key, 1, &text, &len, &count, &trunc, NULL) == 1 &&
		 text != NULL && len == 7 && count == 2, "from 1: one item (%zu bytes)", len);
	free(text);
	text = NULL;
	GB_CHECK(gb_tasks_partial(pl.t, j.key, 9, &text, &len, &count, &trunc, NULL) == 1 &&
		 text != NULL && len == 0 && text[0] == '\0', "from past the end: none");
	free(text);
	atomic_store(&gate, 1);
	GB_CHECK(fake_wait(&j, 5), "the job finishes");
	GB_CHECK(gb_tasks_partial(pl.t, j.key, 0, &text, &len, &count, &trunc, NULL) == 0,
		 "a settled job has no log");
	GB_CHECK(!gb_tasks_note_get(pl.t, j.key, &note), "nor a stage");
	pool_stop(&pl);
	fake_clear(&j);
}

int main(void)
{
	atomic_init(&wakes, 0);
	test_results_in_order();
	test_many_jobs();
	test_oldest_first();
	test_failure();
	test_cancel();
	test_stop_idle_and_stop_all();
	test_stop_all_running();
	test_progress();
	test_shared_progress();
	test_done_despite_late_stop();
	test_partial_log();
	return gb_test_done();
}
