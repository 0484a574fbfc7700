/*
 * tasks.h: the scheduler that spreads the tasks of running jobs over worker threads.
 *
 * A job whose work is n independent tasks plus a reduce (ARCHITECTURE.md, "Jobs as
 * tasks") is published here by the worker that claimed it; from then on every worker
 * that asks for work takes the next task of the oldest published job, so a sweep of 601
 * values keeps every core busy, and a job that was started is finished before the next
 * queued one is claimed. The scheduler knows nothing of jobs, specs or the store: a
 * job is a name (its key), a count of tasks and a table of callbacks, which is what lets
 * a unit test drive it with fake tasks.
 *
 * Life of a published job:
 *   - tasks are handed out in index order; each runs without any lock held, reporting
 *     its own fraction through the progress function it is given;
 *   - each task's result is kept (outs[i]) until the job is settled, so the reduce sees
 *     them in task order whichever thread ran which task;
 *   - a failing task fails the job with its error: the first failure reported wins (the
 *     one in task order when there is a single worker); the tasks not yet handed out are
 *     dropped, and the running ones are told to stop (their progress function returns
 *     non-zero from then on);
 *   - gb_tasks_stop (DELETE, shutdown) does the same without an error;
 *   - the job is settled once no task runs and none is left to hand out: exactly once,
 *     on a worker thread (the one that ran the last task, or one that picks up a stopped
 *     job with nothing running), finish is called without the lock, and the job stays
 *     listed (findable by its key, its progress frozen) until finish returns.
 * The outcome is DONE whenever all n tasks succeeded, even when a stop came after the
 * last task had stopped looking at its progress function.
 *
 * Waiting: the scheduler owns no thread and never blocks. A worker sleeps elsewhere (the
 * job queue, gb_queue_pop_or) with gb_tasks_ready as its wake-up test; the scheduler
 * calls the wake function it was given whenever work appears (a job published, a job
 * stopped with nothing running), never with its own lock held.
 *
 * Thread-safety: every function but new/free may be called from any thread. One mutex
 * guards all jobs; it is held for a few instructions per call (and per progress report,
 * every few milliseconds per running task), never while a callback runs. Lock order:
 * whoever calls gb_tasks_ready may hold its own lock (the queue's); the scheduler never
 * calls out while holding its lock.
 */
#ifndef GB_TASKS_H
#define GB_TASKS_H

#include <stddef.h>

typedef struct gb_tasks gb_tasks;

/* The progress function a task is given: fraction of this task in [0, 1] (other values
 * are ignored); non-zero asks the task to stop. Same shape as core's gb_progress_fn. */
typedef int (*gb_tasks_progress_fn)(double fraction, void *pctx);

/* How a job ended. */
typedef enum gb_tasks_end {
	GB_TASKS_DONE,      /* all n tasks succeeded: outs[0..n-1] in task order */
	GB_TASKS_FAILED,    /* a task failed: err and failed say which */
	GB_TASKS_STOPPED    /* gb_tasks_stop / gb_tasks_stop_all, with their flags */
} gb_tasks_end;

/* What finish is told. Everything it points to belongs to the scheduler and is freed
 * (free_out, free_err) after finish returns. */
typedef struct gb_tasks_outcome {
	gb_tasks_end end;      /* how it ended */
	void *const *outs;     /* n results by task index (NULL where a task did not succeed) */
	size_t n;              /* tasks of the job */
	size_t done;           /* tasks that succeeded */
	void *err;             /* FAILED: the error of the failing task (may be NULL) */
	size_t failed;         /* FAILED: the index of that task */
	unsigned stop;         /* the stop flags the job received (0: none), whatever the end */
	double progress;       /* the job's progress when it settled, in [0, 1] */
} gb_tasks_outcome;

/* The callbacks of one job. ctx is the job's owner data, worker the caller's of
 * gb_tasks_run_one (a worker's own resources, such as its database connection). */
typedef struct gb_tasks_ops {
	/* Run task i. Calls progress(fraction, pctx) every few milliseconds and stops
	 * soon after it returns non-zero. 0 with *out (may be NULL), or non-zero with *err
	 * (may be NULL). */
	int (*run)(void *ctx, void *worker, size_t i, gb_tasks_progress_fn progress,
		   void *pctx, void **out, void **err);
	void (*free_out)(void *out);   /* frees a result; NULL: results are not freed */
	void (*free_err)(void *err);   /* frees an error; NULL: errors are not freed */
	/* The job is settled: called once, as described above. The scheduler does not touch
	 * ctx after finish returns, so finish may free it. */
	void (*finish)(void *ctx, void *worker, const gb_tasks_outcome *o);
	/* Optional (NULL: 0), asked once by gb_tasks_add: 1 when every task reports the
	 * fraction of the whole job rather than its own (a crew of tasks sharing one
	 * computation, such as a basin job's): the job's progress is then the largest
	 * fraction any of its tasks has reported, never less than done / n, and never goes
	 * back; 0: the mean (done + the running tasks' fractions) / n. */
	int (*shared_progress)(void *ctx);
} gb_tasks_ops;

/* A scheduler with no job. wake(wake_ctx) is called when work appears (NULL: never).
 * NULL on ENOMEM. */
gb_tasks *gb_tasks_new(void (*wake)(void *wake_ctx), void *wake_ctx);
/* Free. No job may be published (every finish has returned). NULL is a no-op. */
void gb_tasks_free(gb_tasks *s);

/*
 * Publish a job of n >= 1 tasks under key (copied; at most one published job per key is
 * the caller's promise). ops must outlive the job (a static table). After
 * gb_tasks_stop_all the job is born stopped (with those flags) and runs no task. 0, or -1
 * (n == 0 or ENOMEM): nothing is published and finish is never called.
 */
int gb_tasks_add(gb_tasks *s, const char *key, size_t n, const gb_tasks_ops *ops, void *ctx);

/* 1 when gb_tasks_run_one has something to do. The argument is a gb_tasks *, typed
 * void * to serve as a wake-up test. */
int gb_tasks_ready(void *s);

/*
 * Do one piece of work of the oldest job that has some, on the calling thread: run its
 * next task (and settle the job when that was its last running task), or settle a
 * stopped job that has none running. worker is passed to run and finish. 1 when work was
 * done, 0 when there was none.
 */
int gb_tasks_run_one(gb_tasks *s, void *worker);

/* 1 with *progress = (tasks done + the running tasks' fractions) / n of job key, or 0
 * when no such job is published. */
int gb_tasks_progress(gb_tasks *s, const char *key, double *progress);

/* Stop job key: OR flags (0 counts as 1) into its stop flags, drop its tasks not yet handed
 * out, and make the running ones' progress functions return non-zero. 1 when the job
 * is published (even if it was settling already), else 0. */
int gb_tasks_stop(gb_tasks *s, const char *key, unsigned flags);
/* Stop every published job with flags, and every job published from now on. */
void gb_tasks_stop_all(gb_tasks *s, unsigned flags);

/*
 * What a running task reports besides its fraction, kept with its job until it settles:
 * pctx is the one its progress function was given. gb_tasks_item appends item (len bytes,
 * one JSON value, copied) to the job's partial log, in the order reported: up to
 * GB_TASKS_PARTIAL_MAX bytes a job, past which items are dropped and the log says
 * truncated. gb_tasks_stage records the stage the job is in (the last one reported by
 * any of its tasks; a task reporting its own stage again changes nothing): stage and
 * param are copied (truncated to fit), param NULL for none; its period is none until
 * gb_tasks_period, which records the forcing periods reached in the task's integration in
 * progress (period < 0: none) and makes the task's stage and period the job's together,
 * so that the job never shows one task's stage with another's period.
 */
#define GB_TASKS_PARTIAL_MAX ((size_t)64 << 20)
void gb_tasks_item(void *pctx, const char *item, size_t len);
void gb_tasks_stage(void *pctx, const char *stage, const char *param, double value);
void gb_tasks_period(void *pctx, double period);

/* A job's last reported stage. */
typedef struct gb_tasks_note {
	char stage[32];     /* "" before any report */
	char param[32];     /* "" for none */
	double value;       /* the parameter's value (param != "") */
	double period;      /* forcing periods reached in the run in progress; -1: none */
} gb_tasks_note;

/*
 * The partial log of job key from item index from on: 1 with *text the items from..count-1
 * joined by "," (malloc'd, NUL-terminated, *len bytes; "" when none), *count the items
 * logged so far and *truncated whether any were dropped; 0 when no such job is published
 * (nothing allocated), -1 on ENOMEM. note (may be NULL) gets the job's stage.
 */
int gb_tasks_partial(gb_tasks *s, const char *key, size_t from, char **text, size_t *len,
		     size_t *count, int *truncated, gb_tasks_note *note);
/* 1 with *note the job's last stage, or 0 when no such job is published. */
int gb_tasks_note_get(gb_tasks *s, const char *key, gb_tasks_note *note);

/* Tasks running now, and tasks that succeeded since gb_tasks_new. */
void gb_tasks_counts(gb_tasks *s, size_t *running, unsigned long *completed);

#endif
