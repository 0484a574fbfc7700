/*
 * tasks.c: the task scheduler (see tasks.h for the life of a job).
 *
 * The published jobs form one list, oldest first; it holds as many jobs as there are
 * workers busy with them (a worker claims a new job only when no task is waiting), so
 * every lookup is a short linear scan. Each job keeps counters rather than a state per
 * task: tasks [0, taken) were handed out, done of them succeeded, running are being run.
 * Stopping or failing a job sets taken = n, which is all that dropping the rest takes.
 *
 * Invariants (under mu): done + running <= taken <= n; a job is settled exactly once,
 * by whoever first sees running == 0 and taken == n (the settling flag records it), and
 * nothing writes to it afterwards but gb_tasks_stop's flags. A running task's progress
 * record lives on the stack of the thread that runs it and is linked into its job while
 * the task runs, so the job's progress is a sum over at most one record per worker.
 */
#include "server/tasks.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct gb_tjob gb_tjob;

/* One task being run. */
typedef struct gb_trun {
	struct gb_trun *next;   /* in its job's list of running tasks */
	gb_tjob *job;           /* the job */
	double fraction;        /* last fraction reported, in [0, 1] */
	gb_tasks_note note;     /* its own last stage and period (the job's note is the one
				 * of the task that reported last) */
} gb_trun;

struct gb_tjob {
	gb_tjob *next;              /* the next younger job */
	gb_tasks *owner;            /* the scheduler */
	char *key;                  /* name to look the job up by (malloc'd) */
	const gb_tasks_ops *ops;    /* callbacks (borrowed) */
	void *ctx;                  /* their owner data */
	size_t n;                   /* tasks */
	size_t taken;               /* tasks handed out, or n once stopped or failed */
	size_t done;                /* tasks that succeeded */
	size_t running;             /* tasks being run */
	void **outs;                /* n results by index (NULL until that task succeeds) */
	gb_trun *runs;              /* the running tasks' records */
	double lost;                /* fractions reached by tasks that ended without success */
	int failed;                 /* a task failed */
	size_t failed_i;            /* which (when failed) */
	void *err;                  /* its error (when failed) */
	unsigned stop;              /* stop flags received */
	int settling;               /* finish was called or is being called */
	int shared;                 /* ops->shared_progress said 1: tasks report the job's */
	double shared_max;          /* then: the largest fraction reported */
	char *plog;                 /* the partial log: items back to back (malloc'd) */
	size_t plen, pcap;          /* its bytes, and bytes allocated */
	size_t *poff;               /* item k starts at plog + poff[k] (malloc'd) */
	size_t pn, pncap;           /* items, and offsets allocated */
	int ptrunc;                 /* an item was dropped (cap or ENOMEM) */
	gb_tasks_note note;         /* the last stage reported */
};

struct gb_tasks {
	pthread_mutex_t mu;         /* guards everything below and every job */
	gb_tjob *head;              /* oldest published job */
	gb_tjob *tail;              /* youngest */
	unsigned stop_all;          /* flags of gb_tasks_stop_all: new jobs are born stopped */
	size_t running;             /* tasks being run, all jobs */
	unsigned long completed;    /* tasks that succeeded, ever */
	void (*wake)(void *);       /* called when work appears */
	void *wake_ctx;             /* its argument */
};

gb_tasks *gb_tasks_new(void (*wake)(void *wake_ctx), void *wake_ctx)
{
	gb_tasks *s = calloc(1, sizeof *s);

	if (s == NULL)
		return NULL;
	if (pthread_mutex_init(&s->mu, NULL) != 0) {
		free(s);
		return NULL;
	}
	s->wake = wake;
	s->wake_ctx = wake_ctx;
	return s;
}

void gb_tasks_free(gb_tasks *s)
{
	if (s == NULL)
		return;
	pthread_mutex_destroy(&s->mu);
	free(s);
}

static void gb_tasks_wake(gb_tasks *s)
{
	if (s->wake != NULL)
		s->wake(s->wake_ctx);
}

/* The published job named key, or NULL. Called with mu held. */
static gb_tjob *gb_tasks_find(gb_tasks *s, const char *key)
{
	gb_tjob *j;

	for (j = s->head; j != NULL; j = j->next)
		if (strcmp(j->key, key) == 0)
			return j;
	return NULL;
}

/* Has j work for a worker: a task to hand out, or itself to settle? Called with mu. */
static int gb_tjob_has_work(const gb_tjob *j)
{
	return !j->settling && (j->taken < j->n || j->running == 0);
}

/* The job's progress. Called with mu held. */
static double gb_tjob_progress(const gb_tjob *j)
{
	double sum = (double)j->done + j->lost, p;
	const gb_trun *r;

	if (j->shared) {
		p = (double)j->done / (double)j->n;
		return p > j->shared_max ? p : j->shared_max;
	}
	for (r = j->runs; r != NULL; r = r->next)
		sum += r->fraction;
	p = sum / (double)j->n;
	return p < 0 ? 0 : p > 1 ? 1 : p;
}

/* Drop the tasks not handed out; 1 when j is left for a worker to settle. With mu. */
static int gb_tjob_drop(gb_tjob *j, unsigned flags)
{
	j->stop |= flags;
	if (j->settling)
		return 0;
	j->taken = j->n;
	return j->running == 0;
}

int gb_tasks_add(gb_tasks *s, const char *key, size_t n, const gb_tasks_ops *ops, void *ctx)
{
	gb_tjob *j = n > 0 ? calloc(1, sizeof *j) : NULL;
	int rc = -1;

	if (j == NULL)
		goto cleanup;
	j->owner = s;
	j->note.period = -1;
	j->ops = ops;
	j->ctx = ctx;
	j->n = n;
	j->shared = ops->shared_progress != NULL && ops->shared_progress(ctx) != 0;
	j->key = strdup(key);
	j->outs = calloc(n, sizeof *j->outs);
	if (j->key == NULL || j->outs == NULL)
		goto cleanup;
	pthread_mutex_lock(&s->mu);
	if (s->stop_all)
		gb_tjob_drop(j, s->stop_all);
	if (s->tail != NULL)
		s->tail->next = j;
	else
		s->head = j;
	s->tail = j;
	pthread_mutex_unlock(&s->mu);
	gb_tasks_wake(s);
	rc = 0;
cleanup:
	if (rc != 0 && j != NULL) {
		free(j->key);
		free(j->outs);
		free(j);
	}
	return rc;
}

int gb_tasks_ready(void *arg)
{
	gb_tasks *s = arg;
	gb_tjob *j;

	pthread_mutex_lock(&s->mu);
	for (j = s->head; j != NULL && !gb_tjob_has_work(j); j = j->next)
		;
	pthread_mutex_unlock(&s->mu);
	return j != NULL;
}

/* The progress function of every task: record, and ask to stop once the job stops.
 * A task's fraction never goes back (a kind whose estimate of the work grows as it goes,
 * a continuation finding another branch, would otherwise show 0.17 then 0.12): the
 * record keeps the largest fraction reported, so the job's progress is monotone. */
static int gb_tasks_on_progress(double fraction, void *pctx)
{
	gb_trun *r = pctx;
	gb_tasks *s = r->job->owner;
	int stop;

	pthread_mutex_lock(&s->mu);
	if (fraction >= 0 && fraction <= 1 && fraction > r->fraction)
		r->fraction = fraction;
	stop = r->job->stop != 0 || r->job->failed;
	if (r->job->shared && r->fraction > r->job->shared_max)
		r->job->shared_max = r->fraction;
	pthread_mutex_unlock(&s->mu);
	return stop;
}

/* Call finish for j (marked settling by the caller), then unlink and free it. The
 * fields finish reads are no longer written by anyone: no task runs, none is left. */
static void gb_tjob_settle(gb_tasks *s, gb_tjob *j, void *worker)
{
	gb_tasks_outcome o;
	gb_tjob **pp, *prev = NULL;
	size_t i;

	memset(&o, 0, sizeof o);
	pthread_mutex_lock(&s->mu);
	o.stop = j->stop;
	o.progress = gb_tjob_progress(j);
	pthread_mutex_unlock(&s->mu);
	o.end = j->done == j->n ? GB_TASKS_DONE : j->failed ? GB_TASKS_FAILED
							    : GB_TASKS_STOPPED;
	o.outs = j->outs;
	o.n = j->n;
	o.done = j->done;
	if (o.end == GB_TASKS_FAILED) {
		o.err = j->err;
		o.failed = j->failed_i;
	}
	j->ops->finish(j->ctx, worker, &o);

	pthread_mutex_lock(&s->mu);
	for (pp = &s->head; *pp != j; pp = &(*pp)->next)
		prev = *pp;
	*pp = j->next;
	if (s->tail == j)
		s->tail = prev;
	pthread_mutex_unlock(&s->mu);
	for (i = 0; i < j->n && j->ops->free_out != NULL; i++)
		if (j->outs[i] != NULL)
			j->ops->free_out(j->outs[i]);
	if (j->err != NULL && j->ops->free_err != NULL)
		j->ops->free_err(j->err);
	free(j->outs);
	free(j->plog);
	free(j->poff);
	free(j->key);
	free(j);
}

/* Run task i of j (handed out to this thread, its record r linked) and account for its
 * end; returns 1 when this thread must settle j. */
static int gb_tjob_run(gb_tasks *s, gb_tjob *j, size_t i, gb_trun *r, void *worker)
{
	void *out = NULL, *err = NULL;
	gb_trun **pp;
	int rc, settle;

	rc = j->ops->run(j->ctx, worker, i, gb_tasks_on_progress, r, &out, &err);
	pthread_mutex_lock(&s->mu);
	for (pp = &j->runs; *pp != r; pp = &(*pp)->next)
		;
	*pp = r->next;
	j->running--;
	s->running--;
	if (rc == 0) {
		j->outs[i] = out;
		j->done++;
		s->completed++;
	} else {
		j->lost += r->fraction;
		/* The first failure reported fails the job; a task that ends because the job
		 * was stopped or failed already reports nothing new. */
		if (!j->failed && j->stop == 0) {
			j->failed = 1;
			j->failed_i = i;
			j->err = err;
			err = NULL;
			j->taken = j->n;
		}
	}
	settle = !j->settling && j->running == 0 && j->taken == j->n;
	if (settle)
		j->settling = 1;
	pthread_mutex_unlock(&s->mu);
	if (err != NULL && j->ops->free_err != NULL)
		j->ops->free_err(err);
	return settle;
}

int gb_tasks_run_one(gb_tasks *s, void *worker)
{
	gb_trun r = { NULL, NULL, 0, { "", "", 0, -1 } };
	gb_tjob *j;
	size_t i;

	pthread_mutex_lock(&s->mu);
	for (j = s->head; j != NULL && !gb_tjob_has_work(j); j = j->next)
		;
	if (j == NULL) {
		pthread_mutex_unlock(&s->mu);
		return 0;
	}
	if (j->taken == j->n) {
		/* Stopped with nothing running: settling it is the work. */
		j->settling = 1;
		pthread_mutex_unlock(&s->mu);
		gb_tjob_settle(s, j, worker);
		return 1;
	}
	i = j->taken++;
	j->running++;
	s->running++;
	r.job = j;
	r.next = j->runs;
	j->runs = &r;
	pthread_mutex_unlock(&s->mu);
	if (gb_tjob_run(s, j, i, &r, worker))
		gb_tjob_settle(s, j, worker);
	return 1;
}

int gb_tasks_progress(gb_tasks *s, const char *key, double *progress)
{
	gb_tjob *j;

	pthread_mutex_lock(&s->mu);
	j = gb_tasks_find(s, key);
	if (j != NULL)
		*progress = gb_tjob_progress(j);
	pthread_mutex_unlock(&s->mu);
	return j != NULL;
}

/* Append item to j's log; with mu held. */
static void gb_tjob_log(gb_tjob *j, const char *item, size_t len)
{
	if (j->plen + len > GB_TASKS_PARTIAL_MAX) {
		j->ptrunc = 1;
		return;
	}
	if (j->plen + len > j->pcap) {
		size_t cap = j->pcap ? j->pcap : 4096;
		char *t;

		while (cap < j->plen + len)
			cap *= 2;
		if ((t = realloc(j->plog, cap)) == NULL) {
			j->ptrunc = 1;
			return;
		}
		j->plog = t;
		j->pcap = cap;
	}
	if (j->pn == j->pncap) {
		size_t cap = j->pncap ? 2 * j->pncap : 64, *t = realloc(j->poff, cap * sizeof *t);

		if (t == NULL) {
			j->ptrunc = 1;
			return;
		}
		j->poff = t;
		j->pncap = cap;
	}
	memcpy(j->plog + j->plen, item, len);
	j->poff[j->pn++] = j->plen;
	j->plen += len;
}

void gb_tasks_item(void *pctx, const char *item, size_t len)
{
	gb_trun *r = pctx;
	gb_tasks *s = r->job->owner;

	pthread_mutex_lock(&s->mu);
	gb_tjob_log(r->job, item, len);
	pthread_mutex_unlock(&s->mu);
}

void gb_tasks_stage(void *pctx, const char *stage, const char *param, double value)
{
	gb_trun *r = pctx;
	gb_tasks *s = r->job->owner;
	gb_tasks_note n;

	snprintf(n.stage, sizeof n.stage, "%s", stage != NULL ? stage : "");
	snprintf(n.param, sizeof n.param, "%s", param != NULL ? param : "");
	n.value = param != NULL ? value : 0;
	n.period = -1;
	pthread_mutex_lock(&s->mu);
	/* The same stage again (a kind may report it with every fraction): the task's period
	 * stays, and the job's note is left to the next period, so that the job never shows
	 * a stage with another task's period, nor a running stage without its period. */
	if (strcmp(n.stage, r->note.stage) != 0 || strcmp(n.param, r->note.param) != 0 ||
	    n.value != r->note.value) {
		r->note = n;
		r->job->note = n;
	}
	pthread_mutex_unlock(&s->mu);
}

void gb_tasks_period(void *pctx, double period)
{
	gb_trun *r = pctx;
	gb_tasks *s = r->job->owner;

	pthread_mutex_lock(&s->mu);
	r->note.period = period >= 0 ? period : -1;
	r->job->note = r->note;      /* this task's stage with its period, together */
	pthread_mutex_unlock(&s->mu);
}

int gb_tasks_partial(gb_tasks *s, const char *key, size_t from, char **text, size_t *len,
		     size_t *count, int *truncated, gb_tasks_note *note)
{
	size_t k, n = 0, at = 0;
	gb_tjob *j;
	char *t;

	pthread_mutex_lock(&s->mu);
	j = gb_tasks_find(s, key);
	if (j == NULL) {
		pthread_mutex_unlock(&s->mu);
		return 0;
	}
	if (from > j->pn)
		from = j->pn;
	if (from < j->pn)
		n = j->plen - j->poff[from] + (j->pn - from - 1);
	t = malloc(n + 1);
	if (t != NULL) {
		for (k = from; k < j->pn; k++) {
			size_t end = k + 1 < j->pn ? j->poff[k + 1] : j->plen;

			if (k > from)
				t[at++] = ',';
			memcpy(t + at, j->plog + j->poff[k], end - j->poff[k]);
			at += end - j->poff[k];
		}
		t[at] = '\0';
		*text = t;
		*len = at;
		*count = j->pn;
		*truncated = j->ptrunc;
		if (note != NULL)
			*note = j->note;
	}
	pthread_mutex_unlock(&s->mu);
	return t != NULL ? 1 : -1;
}

int gb_tasks_note_get(gb_tasks *s, const char *key, gb_tasks_note *note)
{
	gb_tjob *j;

	pthread_mutex_lock(&s->mu);
	j = gb_tasks_find(s, key);
	if (j != NULL)
		*note = j->note;
	pthread_mutex_unlock(&s->mu);
	return j != NULL;
}

int gb_tasks_stop(gb_tasks *s, const char *key, unsigned flags)
{
	int wake = 0;
	gb_tjob *j;

	pthread_mutex_lock(&s->mu);
	j = gb_tasks_find(s, key);
	if (j != NULL)
		wake = gb_tjob_drop(j, flags ? flags : 1);
	pthread_mutex_unlock(&s->mu);
	if (wake)
		gb_tasks_wake(s);
	return j != NULL;
}

void gb_tasks_stop_all(gb_tasks *s, unsigned flags)
{
	gb_tjob *j;

	flags = flags ? flags : 1;
	pthread_mutex_lock(&s->mu);
	s->stop_all |= flags;
	for (j = s->head; j != NULL; j = j->next)
		gb_tjob_drop(j, flags);
	pthread_mutex_unlock(&s->mu);
	gb_tasks_wake(s);
}

void gb_tasks_counts(gb_tasks *s, size_t *running, unsigned long *completed)
{
	pthread_mutex_lock(&s->mu);
	if (running != NULL)
		*running = s->running;
	if (completed != NULL)
		*completed = s->completed;
	pthread_mutex_unlock(&s->mu);
}
