/*
 * worker.h: the pool of worker threads that run jobs, and the registry of what is
 * running (job id, progress, cancel).
 *
 * A worker takes an id from the queue, claims the row in the store (queued -> running),
 * re-parses the stored canonical spec, and publishes the job's tasks (gb_job_ntasks) in
 * the task scheduler (tasks.h). Every worker runs tasks of running jobs, oldest job
 * first, before it claims another id, so one job of many tasks uses every worker; the
 * worker that ends a job's last task reduces the results in task order and stores the
 * job's end. A task's progress callback records its fraction in memory and returns
 * non-zero once the job is cancelled, another of its tasks failed, or the pool is
 * stopping. A job's progress is (tasks done + the running tasks' fractions) / n. The end
 * is written to the store before the job leaves the registry, so whoever sees `running`
 * in the store while the daemon is up finds the job here. Progress is kept in memory
 * only (the store's progress is 0 until done, then 1; on cancel, the progress reached).
 *
 * Each worker owns its own store connection. Every state change a worker makes bumps a
 * change counter (gb_pool_changes) that event streams poll to know when to look again.
 * Thread-safety: every function but new/free may be called from any thread.
 */
#ifndef GB_WORKER_H
#define GB_WORKER_H

#include <stddef.h>

#include "server/metrics.h"
#include "server/queue.h"
#include "server/tasks.h"

#define GB_MAX_ATTEMPTS 3  /* crashes of the worker by one job before it ends failed */
#define GB_MAX_INTERRUPTS 25 /* outside kills of the daemon while it ran one job (no crash
			      * recorded: kill -9, the OOM killer) before it ends failed */

typedef struct gb_pool gb_pool;

/* A pool of n workers on the database at path, fed by q; opens their connections but
 * starts no thread. NULL with a message on failure. */
gb_pool *gb_pool_new(const char *path, int n, gb_queue *q, gb_metrics *m,
		     char *err, size_t errsize);
/* Start the threads. 0, or -1 (the threads started are stopped again). */
int gb_pool_start(gb_pool *p);
/* Interrupt running jobs (they go back to queued, to run again from their first task:
 * task results are not persisted), close the queue, join the threads. Idempotent. */
void gb_pool_stop(gb_pool *p);
/* Stop, then free. NULL is a no-op. */
void gb_pool_free(gb_pool *p);

/* Cap every worker's store connection (gb_store_set_max_bytes); 0 or -1 with err. */
int gb_pool_set_store_max_bytes(gb_pool *p, unsigned long long bytes, char *err,
				size_t errsize);
/* Checkpoints of single-task jobs (api.h, gb_task_sink): at most every ms milliseconds,
 * kept in the store's checkpoints table (0: none). Before gb_pool_start; default 0. */
void gb_pool_set_checkpoint_ms(gb_pool *p, unsigned ms);
/* Jobs of at least min_units units run through the launcher cmd (server/launch.h) on
 * the store db; cmd NULL or "": none. Before gb_pool_start. 0, or -1 with a message. */
int gb_pool_set_launcher(gb_pool *p, const char *cmd, size_t min_units, const char *db,
			 char *err, size_t errsize);
int gb_pool_size(const gb_pool *p);
/* 1 with *progress when a worker here is running id, else 0. */
int gb_pool_progress(gb_pool *p, const char *id, double *progress);
/* The partial log of id while a worker here runs it (gb_tasks_partial: the finished
 * values a sweep's tasks reported, from item index from on): 1, 0 when not running here,
 * -1 on ENOMEM. */
int gb_pool_partial(gb_pool *p, const char *id, size_t from, char **text, size_t *len,
		    size_t *count, int *truncated, gb_tasks_note *note);
/* 1 with *note the stage id's tasks last reported, when it is running here, else 0. */
int gb_pool_note(gb_pool *p, const char *id, gb_tasks_note *note);
/* Ask the job id to stop: its running tasks stop through their progress callback, the
 * others are dropped, and it ends cancelled. 1 if it is running here, else 0. */
int gb_pool_cancel(gb_pool *p, const char *id);
/* Tasks running now, and tasks that succeeded since the pool was made (for /metrics). */
void gb_pool_tasks(gb_pool *p, size_t *running, unsigned long *completed);
/* The change counter, and a bump of it for state changes made outside the pool. */
unsigned long gb_pool_changes(gb_pool *p);
void gb_pool_touch(gb_pool *p);

#endif
