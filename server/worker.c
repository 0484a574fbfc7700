/*
 * worker.c: the worker threads (see worker.h).
 *
 * Records (the store's tasks table): a job whose units are its tasks records each task
 * of GB_RECORD_MIN_S or more; a job with units of its own (a micm basin job's slabs of
 * node images, computed inside its crew tasks) records each unit as the sink reports it
 * (gb_run_unit), and then its settling rounds' tasks, reported by the sink with keys
 * past the units (api.h GB_JOB_ROUND_KEY, the rows and bytes of `gimbal run --mpi`),
 * a commit for many (gb_run_row). A later attempt takes them back (gb_run_load_one,
 * gb_run_preload: the slabs and the rounds, whoever recorded them), and the records go
 * once the job ends.
 *
 * Every job runs through the task scheduler (tasks.h), one task per gb_job_run_task,
 * so that all workers help with a job of many tasks and a job of one task runs as
 * before, on the worker that takes its task. A worker's loop: sleep in the queue until
 * the scheduler has work (a task of a running job, oldest job first) or an id arrives;
 * do the scheduler's work first; claim an id only when there is none. The worker that
 * settles a job (the one whose task ended last) reduces the task results in task order
 * and writes the end to the store, with its own connection, before the scheduler drops
 * the job; so whoever sees `running` in the store while the daemon is up finds the job
 * in the scheduler, or in a slot that is claiming it.
 *
 * Task results live in memory until the job is reduced; a job of many tasks records each
 * task that took GB_RECORD_MIN_S or more in the store (the tasks table), and a job of one
 * task (an ihb continuation, a simulate run) keeps a checkpoint of its state there at most
 * every --checkpoint-ms (the checkpoints table, api.h's gb_task_sink). A shutdown stops
 * every job (running tasks through their progress callback) and puts it back to queued;
 * after a restart or a crash it runs again, taking the recorded tasks and going on from
 * the checkpoint instead of redoing them (the restored tasks' finished values
 * /partial lists as those of a task run now).
 *
 * Locks: the pool's mutex guards the slots' claiming fields; it is taken before the
 * scheduler's (gb_pool_cancel) and before the queue's (the wake of gb_tasks_add). The
 * numerics run with no lock held.
 */
#include "server/worker.h"

#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/version.h"
#include "server/clock.h"
#include "server/crash.h"
#include "server/launch.h"
#include "server/log.h"
#include "server/store.h"
#include "server/tasks.h"

/* Stop flags of the scheduler's jobs: why a job stopped (cancel wins). */
enum { GB_POOL_CANCEL = 1u, GB_POOL_SHUTDOWN = 2u };

typedef struct gb_slot {
	struct gb_pool *pool;      /* owner */
	pthread_t thread;          /* the worker */
	gb_store *store;           /* its own connection */
	char id[GB_ID_LEN + 1];    /* job being claimed; valid while claiming */
	int claiming;              /* claiming id and not yet published in the scheduler */
	unsigned stop;             /* stop flags that came while claiming */
} gb_slot;

struct gb_pool {
	pthread_mutex_t mu;        /* guards the slots' id/claiming/stop */
	gb_queue *queue;           /* borrowed: where ids come from */
	gb_metrics *metrics;       /* borrowed */
	gb_tasks *tasks;           /* the tasks of the running jobs */
	gb_slot *slots;            /* n slots */
	int n;                     /* workers */
	int started;               /* threads running (0 before start, after stop) */
	atomic_ulong changes;      /* bumped on every state change */
	gb_launcher launcher;      /* big jobs' launcher (cmd "" for none) */
	unsigned checkpoint_ms;    /* least ms between checkpoints of a task (0: none) */
};

/* A job published in the scheduler: what its callbacks need. Freed by gb_run_finish. */
typedef struct gb_run {
	gb_pool *pool;             /* owner */
	char id[GB_ID_LEN + 1];    /* the job's id */
	gb_job *job;               /* parsed from the stored spec (owned) */
	double t0;                 /* when it was published, gb_clock_s */
	size_t n;                  /* its tasks */
	int launched;              /* run by the launcher: one task that waits for it */
	int units;                 /* tasks run as units (their outputs as bytes), each
				    * one that took GB_RECORD_MIN_S or more recorded in the
				    * store's tasks table, so a restart redoes only the rest */
	unsigned char **pre;       /* units: outputs recorded by an earlier attempt, by
				    * task (NULL where none; taken by the task's run) */
	size_t *prelen;            /* their lengths */
	size_t npre;               /* how many were loaded */
	int own_units;             /* a kind with units of its own (a micm basin job's
				    * slabs of node images): each one its tasks finish is
				    * recorded (the sink's unit callback), and a restart gives
				    * the recorded ones back (gb_job_units_preload) */
	size_t nunits;             /* own_units: how many */
	pthread_mutex_t rmu;       /* own_units: guards the settle rows pending below */
	size_t *rkey;              /* settle tasks of its staged reduce's rounds (keys past
				    * the units, api.h GB_JOB_ROUND_KEY) finished and not yet
				    * recorded: their keys, bytes (malloc'd) and lengths */
	unsigned char **rbytes;
	size_t *rlen;
	size_t nrow, caprow;
	double rt0;                /* gb_clock_s when the oldest pending one came */
	unsigned long rrecorded;   /* settle tasks recorded by this attempt */
	size_t rpre;               /* settle tasks an earlier attempt recorded, given to the
				    * job (gb_job_rounds_preload) */
	void *resume;              /* a single task: the checkpoint an earlier attempt kept
				    * (malloc'd; NULL: none), and its bytes */
	size_t resume_len;
	unsigned long saves;       /* checkpoints kept by this attempt */
} gb_run;

/* The sink context of a running task: where its items, stages and checkpoints go. */
typedef struct gb_run_sink {
	void *pctx;                /* the scheduler's progress context of the task */
	gb_run *run;               /* its job */
	gb_slot *slot;             /* the worker running it (its store connection) */
} gb_run_sink;

/* A unit's output as the scheduler keeps it. */
typedef struct gb_unit_out {
	unsigned char *bytes;
	size_t len;
} gb_unit_out;

/*
 * A task output is recorded when the task took at least this long: each record is a
 * commit (an fsync with synchronous=FULL, a few ms on a disk), so a sweep of 601 short
 * tasks is not slowed by 601 of them, while a long job's finished work survives a crash
 * or a kill; a task shorter than this is cheaper to redo than to record.
 */
#define GB_RECORD_MIN_S 0.2

static void gb_run_rows_drop(gb_run *r)
{
	size_t i;

	for (i = 0; i < r->nrow; i++)
		free(r->rbytes[i]);
	r->nrow = 0;
}

static void gb_run_free(gb_run *r)
{
	size_t i;

	if (r == NULL)
		return;
	if (r->own_units) {
		gb_run_rows_drop(r);
		free(r->rkey);
		free(r->rbytes);
		free(r->rlen);
		pthread_mutex_destroy(&r->rmu);
	}
	for (i = 0; r->pre != NULL && i < r->n; i++)
		free(r->pre[i]);
	free(r->resume);
	free(r->pre);
	free(r->prelen);
	gb_job_free(r->job);
	free(r);
}

static void gb_pool_wake(void *queue)
{
	gb_queue_wake(queue);
}

gb_pool *gb_pool_new(const char *path, int n, gb_queue *q, gb_metrics *m,
		     char *err, size_t errsize)
{
	gb_pool *p = calloc(1, sizeof *p);
	int i;

	if (p == NULL || (p->slots = calloc((size_t)n, sizeof *p->slots)) == NULL ||
	    (p->tasks = gb_tasks_new(gb_pool_wake, q)) == NULL) {
		snprintf(err, errsize, "out of memory");
		if (p != NULL)
			free(p->slots);
		free(p);
		return NULL;
	}
	pthread_mutex_init(&p->mu, NULL);
	atomic_init(&p->changes, 0);
	p->queue = q;
	p->metrics = m;
	p->n = n;
	for (i = 0; i < n; i++) {
		p->slots[i].pool = p;
		p->slots[i].store = gb_store_new(path, err, errsize);
		if (p->slots[i].store == NULL) {
			gb_pool_free(p);
			return NULL;
		}
	}
	return p;
}

int gb_pool_set_store_max_bytes(gb_pool *p, unsigned long long bytes, char *err,
				size_t errsize)
{
	int i;

	for (i = 0; i < p->n; i++)
		if (gb_store_set_max_bytes(p->slots[i].store, bytes) != GB_STORE_OK) {
			snprintf(err, errsize, "%s", gb_store_errmsg(p->slots[i].store));
			return -1;
		}
	return 0;
}

int gb_pool_set_launcher(gb_pool *p, const char *cmd, size_t min_units, const char *db,
			 char *err, size_t errsize)
{
	return gb_launcher_init(&p->launcher, cmd, min_units, db, err, errsize);
}

void gb_pool_set_checkpoint_ms(gb_pool *p, unsigned ms)
{
	p->checkpoint_ms = ms;
}

int gb_pool_size(const gb_pool *p)
{
	return p->n;
}

unsigned long gb_pool_changes(gb_pool *p)
{
	return atomic_load(&p->changes);
}

void gb_pool_touch(gb_pool *p)
{
	atomic_fetch_add(&p->changes, 1);
}

void gb_pool_tasks(gb_pool *p, size_t *running, unsigned long *completed)
{
	gb_tasks_counts(p->tasks, running, completed);
}

/* The slot claiming id, or NULL. Called with mu held. */
static gb_slot *gb_pool_claimer(gb_pool *p, const char *id)
{
	int i;

	for (i = 0; i < p->n; i++)
		if (p->slots[i].claiming && strcmp(p->slots[i].id, id) == 0)
			return &p->slots[i];
	return NULL;
}

int gb_pool_progress(gb_pool *p, const char *id, double *progress)
{
	int found = gb_tasks_progress(p->tasks, id, progress);

	if (found)
		return 1;
	pthread_mutex_lock(&p->mu);
	found = gb_pool_claimer(p, id) != NULL;
	pthread_mutex_unlock(&p->mu);
	if (found)
		*progress = 0;
	return found;
}

int gb_pool_partial(gb_pool *p, const char *id, size_t from, char **text, size_t *len,
		    size_t *count, int *truncated, gb_tasks_note *note)
{
	return gb_tasks_partial(p->tasks, id, from, text, len, count, truncated, note);
}

int gb_pool_note(gb_pool *p, const char *id, gb_tasks_note *note)
{
	return gb_tasks_note_get(p->tasks, id, note);
}

int gb_pool_cancel(gb_pool *p, const char *id)
{
	gb_slot *s;
	int found;

	pthread_mutex_lock(&p->mu);
	found = gb_tasks_stop(p->tasks, id, GB_POOL_CANCEL);
	if (!found && (s = gb_pool_claimer(p, id)) != NULL) {
		s->stop |= GB_POOL_CANCEL;
		found = 1;
	}
	pthread_mutex_unlock(&p->mu);
	return found;
}

/* Write the end of a run; retried, since a lost write leaves the row running until
 * the next start. A result the store has no room for (a full disk, or --store-max-bytes)
 * is not retried: the job ends failed with a 507 store-full problem instead (a small
 * write, which the room freed by the rolled-back one usually takes), so it is neither
 * lost in `running` nor rerun after every start. Returns the state stored (st, or
 * failed), or -1 when nothing could be stored. */
static int gb_slot_finish(gb_slot *s, const char *id, gb_state st, const char *result,
			  size_t len, const char *error, double progress)
{
	struct timespec pause = { 0, 100 * 1000 * 1000 };
	int rc = GB_STORE_ERROR, i;

	for (i = 0; i < 3 && rc == GB_STORE_ERROR; i++) {
		if (i > 0)
			nanosleep(&pause, NULL);
		rc = st == GB_STATE_QUEUED ? gb_store_requeue(s->store, id)
					   : gb_store_finish(s->store, id, st, result, len, error,
							     progress);
		if (rc == GB_STORE_ERROR && st == GB_STATE_DONE && gb_store_full(s->store)) {
			char instance[16 + GB_ID_LEN], *text;
			gb_problem prob;

			gb_log_job(id, "no room in the store for its %zu-byte result: %s", len,
				   gb_store_errmsg(s->store));
			snprintf(instance, sizeof instance, "/v1/jobs/%s", id);
			gb_problem_set(&prob, 507, "store-full", NULL, NULL,
				       "the result (%zu bytes) does not fit in the store (the disk "
				       "is full, or the store reached --store-max-bytes): free "
				       "space or raise the cap, then submit the job again", len);
			text = gb_problem_json(&prob, instance);
			st = GB_STATE_FAILED;
			rc = gb_store_finish(s->store, id, st, NULL, 0,
					     text != NULL ? text : "{\"status\":507}", progress);
			free(text);
		}
	}
	if (rc == GB_STORE_ERROR) {
		gb_log_job(id, "cannot store its end (%s): %s", gb_state_str(st),
		       gb_store_errmsg(s->store));
		return -1;
	}
	return (int)st;
}

/* The sink of a task (api.h): its items and stages go to the scheduler's job, found by
 * the task's progress context; a unit of the job's own finished in it, and a
 * checkpoint, go to the store of the worker running the task. */
static void gb_run_item(const char *json, size_t len, void *ctx)
{
	gb_tasks_item(((gb_run_sink *)ctx)->pctx, json, len);
}

static void gb_run_stage(const char *stage, const char *param, double value, void *ctx)
{
	gb_tasks_stage(((gb_run_sink *)ctx)->pctx, stage, param, value);
}

/*
 * A settle task's bytes wait to be recorded with others, in one commit: a basin job's
 * settle tasks (512 cells, from microseconds in an image round to tens of ms) are too
 * many and too short for a commit (an fsync) each. The pending rows are written when
 * the oldest has waited GB_RECORD_MIN_S, when a task of the next round comes (so a round
 * is on disk once the next one runs), and by finish when a shutdown puts the job back
 * to queued; a kill -9 loses at most GB_RECORD_MIN_S of settle tasks, which the restart
 * runs again. The rows are swapped out under rmu and written without it, with the
 * store of the worker whose task came.
 */
static void gb_run_rows_flush(gb_run *r, gb_store *store)
{
	size_t *key, n, i;
	unsigned char **bytes;
	size_t *len;

	pthread_mutex_lock(&r->rmu);
	key = r->rkey;
	bytes = r->rbytes;
	len = r->rlen;
	n = r->nrow;
	r->rkey = NULL;
	r->rbytes = NULL;
	r->rlen = NULL;
	r->nrow = r->caprow = 0;
	pthread_mutex_unlock(&r->rmu);
	if (n > 0 && gb_store_task_record_many(store, r->id, n, key,
					       (const void *const *)bytes, len) != GB_STORE_OK)
		gb_log_job(r->id, "%zu settle tasks: not recorded (%s); a restart redoes them", n,
			   gb_store_errmsg(store));
	else if (n > 0) {
		pthread_mutex_lock(&r->rmu);
		r->rrecorded += n;
		pthread_mutex_unlock(&r->rmu);
	}
	for (i = 0; i < n; i++)
		free(bytes[i]);
	free(key);
	free(bytes);
	free(len);
}

/* The round of a row past the units. */
static size_t gb_run_row_round(const gb_run *r, size_t key)
{
	return (key - r->nunits) >> 20;
}

static void gb_run_row(gb_run_sink *k, size_t key, const unsigned char *bytes, size_t len)
{
	gb_run *r = k->run;
	unsigned char *copy = malloc(len ? len : 1);
	double now = gb_clock_s();
	int flush = 0, ok = copy != NULL;

	pthread_mutex_lock(&r->rmu);
	if (r->nrow > 0 && gb_run_row_round(r, r->rkey[0]) != gb_run_row_round(r, key))
		flush = 1;     /* the round before is complete: write it first */
	pthread_mutex_unlock(&r->rmu);
	if (flush)
		gb_run_rows_flush(r, k->slot->store);
	pthread_mutex_lock(&r->rmu);
	if (ok && r->nrow == r->caprow) {
		size_t cap = r->caprow ? 2 * r->caprow : 64, *tk, *tl;
		unsigned char **tb;

		tk = realloc(r->rkey, cap * sizeof *tk);
		if (tk != NULL)
			r->rkey = tk;
		tb = realloc(r->rbytes, cap * sizeof *tb);
		if (tb != NULL)
			r->rbytes = tb;
		tl = realloc(r->rlen, cap * sizeof *tl);
		if (tl != NULL)
			r->rlen = tl;
		ok = tk != NULL && tb != NULL && tl != NULL;
		if (ok)
			r->caprow = cap;
	}
	if (ok) {
		memcpy(copy, bytes, len);
		if (r->nrow == 0)
			r->rt0 = now;
		r->rkey[r->nrow] = key;
		r->rbytes[r->nrow] = copy;
		r->rlen[r->nrow] = len;
		r->nrow++;
		copy = NULL;
	}
	flush = r->nrow > 0 && now - r->rt0 >= GB_RECORD_MIN_S;
	pthread_mutex_unlock(&r->rmu);
	free(copy);    /* out of memory: a restart runs that task again */
	if (flush)
		gb_run_rows_flush(r, k->slot->store);
}

static void gb_run_unit(size_t i, const unsigned char *bytes, size_t len, void *ctx)
{
	gb_run_sink *k = ctx;

	if (!k->run->own_units)
		return;
	if (i >= k->run->nunits) {   /* a settle task of a round */
		gb_run_row(k, i, bytes, len);
		return;
	}
	if (gb_store_task_record(k->slot->store, k->run->id, i, bytes, len) != GB_STORE_OK)
		gb_log_job(k->run->id, "unit %zu: not recorded (%s); a restart redoes it", i,
			   gb_store_errmsg(k->slot->store));
}

static void gb_run_period(double period, void *ctx)
{
	gb_tasks_period(((gb_run_sink *)ctx)->pctx, period);
}

/* A task's checkpoint, into the store (a failed write is logged: the next one, or the
 * run from the start, makes up for it). */
static void gb_run_checkpoint(const void *bytes, size_t len, void *ctx)
{
	gb_run_sink *k = ctx;

	if (gb_store_ckpt_put(k->slot->store, k->run->id, bytes, len) != GB_STORE_OK)
		gb_log_job(k->run->id, "checkpoint of %zu bytes not kept: %s", len,
			   gb_store_errmsg(k->slot->store));
	else
		k->run->saves++;
}

static void gb_run_note(const char *text, void *ctx)
{
	gb_log_job(((gb_run_sink *)ctx)->run->id, "%s", text);
}

/* gb_tasks_ops.run: task i of the job, with its problem (malloc'd) as the error. */
static int gb_run_task(void *ctx, void *worker, size_t i, gb_tasks_progress_fn progress,
		       void *pctx, void **out, void **err)
{
	gb_run *r = ctx;
	gb_slot *s = worker;
	gb_problem scratch, *p = calloc(1, sizeof *p);
	gb_run_sink k = { pctx, r, s };
	gb_task_sink sink = { .item = gb_run_item, .stage = gb_run_stage, .ctx = &k,
			      .period = gb_run_period, .unit = gb_run_unit,
			      .note = gb_run_note };
	gb_task_result *res = NULL;
	gb_status rc;

	if (r->launched) {
		rc = gb_launch_run(&r->pool->launcher, r->id, r->job, s->store, progress, pctx,
				   &sink, p != NULL ? p : &scratch);
		if (rc == GB_OK) {
			free(p);
			*out = NULL;
			return 0;
		}
		*err = p;
		return (int)rc;
	}
	if (r->n == 1 && r->pool->checkpoint_ms > 0) {
		/* one task: it keeps checkpoints, and goes on from an earlier attempt's */
		sink.checkpoint = gb_run_checkpoint;
		sink.checkpoint_every_s = 1e-3 * r->pool->checkpoint_ms;
		sink.resume = r->resume;
		sink.resume_len = r->resume_len;
	}
	rc = gb_job_run_task_sink(r->job, i, progress, pctx, &sink, &res,
				  p != NULL ? p : &scratch);
	if (rc == GB_OK && res == NULL) {
		rc = GB_EINTERNAL;
		gb_problem_set(p != NULL ? p : &scratch, 500, "job-failed", NULL, NULL,
			       "task %zu gave no result", i);
	}
	if (rc == GB_OK) {
		free(p);
		*out = res;
		return 0;
	}
	*err = p;  /* NULL when even that allocation failed: finish says so */
	return (int)rc;
}

static void gb_run_free_out(void *out)
{
	gb_task_result_free(out);
}

/* gb_tasks_ops.run of a job run as units: the recorded output of task i, or the unit
 * run now (and recorded when it took GB_RECORD_MIN_S or more). */
static int gb_run_unit_task(void *ctx, void *worker, size_t i, gb_tasks_progress_fn progress,
			    void *pctx, void **out, void **err)
{
	gb_run *r = ctx;
	gb_slot *s = worker;
	gb_problem *p = calloc(1, sizeof *p);
	gb_unit_out *u = calloc(1, sizeof *u);
	gb_run_sink k = { pctx, r, s };
	gb_task_sink sink = { .item = gb_run_item, .stage = gb_run_stage, .ctx = &k,
			      .period = gb_run_period, .note = gb_run_note };
	double t0 = gb_clock_s();
	gb_status rc;

	if (p == NULL || u == NULL) {
		free(u);
		*err = p;
		if (p != NULL)
			gb_problem_set(p, 500, "out-of-memory", NULL, NULL, "out of memory");
		return (int)GB_ENOMEM;
	}
	if (r->pre[i] != NULL) {   /* tasks are distinct: no other thread touches pre[i] */
		u->bytes = r->pre[i];
		u->len = r->prelen[i];
		r->pre[i] = NULL;
		/* its finished values are listed as if it had run now (at /partial) */
		if (gb_job_unit_items(r->job, i, u->bytes, u->len, &sink) != GB_OK)
			gb_log_job(r->id, "task %zu: its recorded values are not listed", i);
		progress(1.0, pctx);
		free(p);
		*out = u;
		return 0;
	}
	rc = gb_job_run_unit_sink(r->job, i, progress, pctx, &sink, &u->bytes, &u->len, p);
	if (rc != GB_OK) {
		free(u);
		*err = p;
		return (int)rc;
	}
	if (gb_clock_s() - t0 >= GB_RECORD_MIN_S &&
	    gb_store_task_record(s->store, r->id, i, u->bytes, u->len) != GB_STORE_OK)
		gb_log_job(r->id, "task %zu: not recorded (%s); a restart redoes it", i,
			   gb_store_errmsg(s->store));
	free(p);
	*out = u;
	return 0;
}

static void gb_run_free_unit_out(void *out)
{
	gb_unit_out *u = out;

	if (u != NULL)
		free(u->bytes);
	free(u);
}

/* gb_store_task_each: an earlier attempt's output of a task, kept when its hash holds. */
static int gb_run_load_one(size_t task, const char *hash, const void *bytes, size_t len,
			   void *ctx)
{
	gb_run *r = ctx;
	char h[GB_ID_LEN + 1];

	if (task >= r->n || r->pre[task] != NULL || gb_hash_bytes(bytes, len, h) != 0 ||
	    strcmp(h, hash) != 0)
		return 0;
	r->pre[task] = malloc(len > 0 ? len : 1);
	if (r->pre[task] == NULL)
		return 0;            /* out of memory: that task is run again */
	memcpy(r->pre[task], bytes, len);
	r->prelen[task] = len;
	r->npre++;
	return 0;
}

/* gb_store_task_each for a job with units of its own: the recorded units kept by unit. */
typedef struct gb_run_kept {
	gb_run *r;
	unsigned char **b;
	size_t *l;
	size_t *rkey;              /* rows past the units (settle tasks of the rounds) */
	unsigned char **rb;
	size_t *rl;
	size_t nr, capr;
} gb_run_kept;

static int gb_run_keep_one(size_t task, const char *hash, const void *bytes, size_t len,
			   void *ctx)
{
	gb_run_kept *k = ctx;
	char h[GB_ID_LEN + 1];

	if (task >= k->r->nunits) {  /* a settle task of a round: hash checked as a unit's */
		if (gb_hash_bytes(bytes, len, h) != 0 || strcmp(h, hash) != 0)
			return 0;
		if (k->nr == k->capr) {
			size_t cap = k->capr ? 2 * k->capr : 64, *tk, *tl;
			unsigned char **tb;

			if ((tk = realloc(k->rkey, cap * sizeof *tk)) != NULL)
				k->rkey = tk;
			if ((tb = realloc(k->rb, cap * sizeof *tb)) != NULL)
				k->rb = tb;
			if ((tl = realloc(k->rl, cap * sizeof *tl)) != NULL)
				k->rl = tl;
			if (tk == NULL || tb == NULL || tl == NULL)
				return 0;    /* out of memory: that task is run again */
			k->capr = cap;
		}
		if ((k->rb[k->nr] = malloc(len > 0 ? len : 1)) == NULL)
			return 0;
		memcpy(k->rb[k->nr], bytes, len);
		k->rkey[k->nr] = task;
		k->rl[k->nr] = len;
		k->nr++;
		return 0;
	}
	if (k->b[task] != NULL || gb_hash_bytes(bytes, len, h) != 0 || strcmp(h, hash) != 0)
		return 0;
	k->b[task] = malloc(len > 0 ? len : 1);
	if (k->b[task] == NULL)
		return 0;            /* out of memory: that unit is computed again */
	memcpy(k->b[task], bytes, len);
	k->l[task] = len;
	return 0;
}

/* A job with units of its own: the units an earlier attempt recorded, given to the job
 * (gb_job_units_preload), which loads them in place of computing them; r->npre says how
 * many it took. */
static void gb_run_preload(gb_slot *s, gb_run *r)
{
	gb_run_kept k = { r, calloc(r->nunits, sizeof *k.b), calloc(r->nunits, sizeof *k.l),
			  NULL, NULL, NULL, 0, 0 };
	size_t i;

	if (k.b != NULL && k.l != NULL) {
		if (gb_store_task_each(s->store, r->id, gb_run_keep_one, &k) == GB_STORE_OK) {
			r->npre = gb_job_units_preload(r->job, (const unsigned char *const *)k.b,
						       k.l);
			/* the settle tasks too (rows in key order), whether recorded by an
			 * earlier attempt here or by `gimbal run --mpi` on this store */
			if (k.nr > 0)
				r->rpre = gb_job_rounds_preload(r->job, k.nr, k.rkey,
								(const unsigned char *const *)k.rb,
								k.rl);
		} else {
			gb_log_job(r->id, "unit records not read (%s): every unit runs",
				   gb_store_errmsg(s->store));
		}
	}
	for (i = 0; k.b != NULL && i < r->nunits; i++)
		free(k.b[i]);
	for (i = 0; i < k.nr; i++)
		free(k.rb[i]);
	free(k.b);
	free(k.l);
	free(k.rkey);
	free(k.rb);
	free(k.rl);
}

/* The result of a job whose tasks all succeeded: reduce them in task order. */
static gb_status gb_run_reduce(gb_run *r, const gb_tasks_outcome *o, char **result,
			       size_t *len, gb_problem *prob)
{
	gb_task_result **res;
	gb_status rc;
	size_t i;

	if (r->units) {
		const unsigned char **b = malloc(o->n * sizeof *b);
		size_t *l = malloc(o->n * sizeof *l);

		rc = GB_ENOMEM;
		if (b == NULL || l == NULL) {
			gb_problem_set(prob, 500, "out-of-memory", NULL, NULL, "out of memory");
		} else {
			for (i = 0; i < o->n; i++) {
				const gb_unit_out *u = o->outs[i];

				b[i] = u->bytes;
				l[i] = u->len;
			}
			rc = gb_job_reduce_units(r->job, b, l, result, len, prob);
		}
		free(b);
		free(l);
		goto check;
	}
	res = malloc(o->n * sizeof *res);
	if (res == NULL) {
		gb_problem_set(prob, 500, "out-of-memory", NULL, NULL, "out of memory");
		return GB_ENOMEM;
	}
	for (i = 0; i < o->n; i++)
		res[i] = o->outs[i];
	rc = gb_job_reduce(r->job, res, result, len, prob);
	free(res);
check:
	if (rc == GB_OK && *result == NULL) {
		rc = GB_EINTERNAL;
		gb_problem_set(prob, 500, "job-failed", NULL, NULL, "the run gave no result");
	}
	return rc;
}

/* gb_tasks_ops.finish: the state the job ends in, stored; then r is freed. */
static void gb_run_finish(void *ctx, void *worker, const gb_tasks_outcome *o)
{
	gb_run *r = ctx;
	gb_slot *s = worker;
	char instance[16 + GB_ID_LEN], *result = NULL, *error = NULL;
	double dt = gb_clock_s() - r->t0;
	gb_state end = GB_STATE_FAILED;
	gb_problem prob = { 0 };
	size_t len = 0;

	snprintf(instance, sizeof instance, "/v1/jobs/%s", r->id);
	if (o->end == GB_TASKS_DONE && r->launched) {
		gb_state st;

		/* the launched run stored the result as done: read it back */
		if (gb_store_result(s->store, r->id, &st, &result, &len) == GB_STORE_OK &&
		    st == GB_STATE_DONE)
			end = GB_STATE_DONE;
		else
			gb_problem_set(&prob, 500, "job-failed", NULL, NULL, "the launched run "
				       "ended without storing a result");
	} else if (o->end == GB_TASKS_DONE) {
		if (gb_run_reduce(r, o, &result, &len, &prob) == GB_OK)
			end = GB_STATE_DONE;
	} else if (o->end == GB_TASKS_FAILED) {
		if (o->err != NULL)
			prob = *(const gb_problem *)o->err;
		else
			gb_problem_set(&prob, 500, "out-of-memory", NULL, NULL,
				       "task %zu failed and its problem was lost (out of memory)",
				       o->failed);
	} else if (o->stop & GB_POOL_CANCEL) {
		end = GB_STATE_CANCELLED;
		gb_problem_set(&prob, 409, "cancelled", NULL, NULL,
			       "the job was cancelled by DELETE %s while running", instance);
	} else {
		end = GB_STATE_QUEUED;
	}
	if (end == GB_STATE_FAILED || end == GB_STATE_CANCELLED)
		error = gb_problem_json(&prob, instance);
	if (gb_slot_finish(s, r->id, end, result, len, error, o->progress) ==
	    (int)GB_STATE_FAILED && end == GB_STATE_DONE) {
		end = GB_STATE_FAILED;
		snprintf(prob.detail, sizeof prob.detail, "no room in the store for the result");
	}
	if (r->own_units && end == GB_STATE_QUEUED)
		gb_run_rows_flush(r, s->store);   /* a shutdown: the rounds so far stay */
	gb_crash_ended(r->id);
	if ((r->units || r->own_units) && end != GB_STATE_QUEUED &&
	    gb_store_task_clear(s->store, r->id) != GB_STORE_OK)
		gb_log_job(r->id, "its task records stay (%s)", gb_store_errmsg(s->store));
	if ((r->saves > 0 || r->resume != NULL) && end != GB_STATE_QUEUED &&
	    gb_store_ckpt_clear(s->store, r->id) != GB_STORE_OK)
		gb_log_job(r->id, "its checkpoint stays (%s)", gb_store_errmsg(s->store));
	if (end != GB_STATE_QUEUED) {
		gb_metrics_completed(r->pool->metrics, end, dt);
		gb_metrics_run_time(r->pool->metrics, gb_job_kind(r->job), dt);
	}
	gb_pool_touch(r->pool);
	if (r->own_units && (r->rrecorded > 0 || r->rpre > 0))
		gb_log_job(r->id, "settle tasks of its rounds: %zu recorded by an earlier attempt, "
			   "%lu recorded by this one", r->rpre, r->rrecorded);
	gb_log_job(r->id, "%s after %.3f s (%zu of %zu tasks done, %lu checkpoints kept)%s%s",
	       end == GB_STATE_QUEUED ? "interrupted by shutdown, back to queued"
				      : gb_state_str(end), dt, o->done, o->n, r->saves,
	       end == GB_STATE_FAILED ? ": " : "", end == GB_STATE_FAILED ? prob.detail : "");
	free(result);
	free(error);
	gb_run_free(r);
}

/* gb_tasks_ops.shared_progress: the kind's (a basin job's crew reports the job's). */
static int gb_run_shared(void *ctx)
{
	return gb_job_shared_progress(((const gb_run *)ctx)->job);
}

static const gb_tasks_ops gb_run_ops = {
	gb_run_task, gb_run_free_out, free, gb_run_finish, gb_run_shared
};

static const gb_tasks_ops gb_run_unit_ops = {
	gb_run_unit_task, gb_run_free_unit_out, free, gb_run_finish, gb_run_shared
};

/* A claimed job that cannot run: store it failed with prob. */
static void gb_slot_refuse(gb_slot *s, const char *id, const gb_problem *prob)
{
	char *error = gb_problem_json(prob, NULL);

	gb_slot_finish(s, id, GB_STATE_FAILED, NULL, 0, error, 0);
	gb_metrics_completed(s->pool->metrics, GB_STATE_FAILED, 0);
	gb_pool_touch(s->pool);
	free(error);
}

/* Parse the stored spec of id into a run; NULL with prob filled. */
static gb_run *gb_slot_parse(gb_slot *s, const char *id, const char *spec,
			     gb_problem *prob)
{
	char check[GB_ID_LEN + 1];
	gb_job *job = gb_job_parse(spec, strlen(spec), prob);
	gb_run *r = NULL;

	if (job != NULL && (gb_job_id_get(job, check) != 0 || strcmp(check, id) != 0)) {
		/* The stored spec hashes to another id: written by another core version. */
		gb_problem_set(prob, 500, "job-failed", NULL, NULL, "the stored spec does not "
			       "hash to this job's id under core %s; submit it again",
			       gb_core_version());
		goto cleanup;
	}
	if (job == NULL)
		goto cleanup;
	r = calloc(1, sizeof *r);
	if (r == NULL) {
		gb_problem_set(prob, 500, "out-of-memory", NULL, NULL, "out of memory");
		goto cleanup;
	}
	r->pool = s->pool;
	memcpy(r->id, id, sizeof r->id);
	r->job = job;
	r->n = gb_job_ntasks(job);
	if (gb_launcher_wants(&s->pool->launcher, job)) {
		r->launched = 1;
		r->n = 1;
	} else if (r->n > 1 && gb_job_units_are_tasks(job)) {
		r->units = 1;
		r->pre = calloc(r->n, sizeof *r->pre);
		r->prelen = calloc(r->n, sizeof *r->prelen);
		if (r->pre == NULL || r->prelen == NULL) {
			gb_problem_set(prob, 500, "out-of-memory", NULL, NULL, "out of memory");
			r->job = job;
			job = NULL;
			gb_run_free(r);
			r = NULL;
			goto cleanup;
		}
		if (gb_store_task_each(s->store, id, gb_run_load_one, r) != GB_STORE_OK)
			gb_log_job(id, "task records not read (%s): every task runs",
				   gb_store_errmsg(s->store));
	} else if (!gb_job_units_are_tasks(job) && gb_job_nunits(job) > 1) {
		r->nunits = gb_job_nunits(job);
		if (pthread_mutex_init(&r->rmu, NULL) != 0) {
			gb_problem_set(prob, 500, "out-of-memory", NULL, NULL, "no mutex");
			gb_run_free(r);
			r = NULL;
			goto cleanup;
		}
		r->own_units = 1;
		gb_run_preload(s, r);
	} else if (r->n == 1 &&
		   gb_store_ckpt_get(s->store, id, &r->resume, &r->resume_len) == GB_STORE_ERROR) {
		gb_log_job(id, "checkpoint not read (%s): it runs from the start",
			   gb_store_errmsg(s->store));
	}
	r->t0 = gb_clock_s();
	job = NULL;
cleanup:
	gb_job_free(job);
	return r;
}

/* Claim id and publish its tasks (this worker then helps with them like any other). */
static void gb_slot_take(gb_slot *s, const char *id, double waited)
{
	gb_pool *p = s->pool;
	gb_problem prob = { 0 };
	gb_run *r = NULL;
	char *spec = NULL;
	int attempts = 0, rc, claimed = 0, published = 0;

	pthread_mutex_lock(&p->mu);
	memcpy(s->id, id, sizeof s->id);
	s->claiming = 1;
	s->stop = 0;
	pthread_mutex_unlock(&p->mu);
	rc = gb_store_claim(s->store, id, &spec, &attempts);
	if (rc != GB_STORE_OK) {
		if (rc == GB_STORE_ERROR)
			gb_log_job(id, "cannot claim: %s", gb_store_errmsg(s->store));
		goto cleanup;
	}
	gb_crash_running(id);
	claimed = 1;
	gb_metrics_queue_wait(p->metrics, waited);
	gb_pool_touch(p);
	r = gb_slot_parse(s, id, spec, &prob);
	if (r == NULL) {
		gb_slot_refuse(s, id, &prob);
		goto cleanup;
	}
	if (r->launched)
		gb_log_job(id, "running (attempt %d) through the launcher (%zu units): %s",
		       attempts, gb_job_nunits(r->job), p->launcher.cmd);
	else
		gb_log_job(id, "running (attempt %d, %zu task%s)", attempts, r->n,
		       r->n == 1 ? "" : "s");
	/* Published and the claim flag dropped under one lock, so a DELETE meanwhile finds
	 * the job in one place or the other, and its stop is passed on. */
	pthread_mutex_lock(&p->mu);
	if (r->npre > 0 && r->own_units)
		gb_log_job(id, "%zu of its %zu units were recorded by an earlier attempt: not "
			   "run again", r->npre, r->nunits);
	else if (r->npre > 0)
		gb_log_job(id, "%zu of its %zu tasks were recorded by an earlier attempt: not "
			   "run again", r->npre, r->n);
	if (r->rpre > 0 && r->own_units)
		gb_log_job(id, "%zu settle tasks of its rounds were recorded by an earlier "
			   "attempt: loaded as their rounds begin", r->rpre);
	rc = gb_tasks_add(p->tasks, id, r->n, r->units ? &gb_run_unit_ops : &gb_run_ops, r);
	if (rc == 0 && s->stop != 0)
		gb_tasks_stop(p->tasks, id, s->stop);
	s->claiming = 0;
	pthread_mutex_unlock(&p->mu);
	if (rc == 0) {
		r = NULL;  /* the scheduler's now, freed by gb_run_finish */
		published = 1;
	} else {
		gb_problem_set(&prob, 500, "out-of-memory", NULL, NULL,
			       "out of memory while publishing the job's %zu tasks", r->n);
		gb_slot_refuse(s, id, &prob);
	}
cleanup:
	if (claimed && !published)
		gb_crash_ended(id);
	pthread_mutex_lock(&p->mu);
	s->claiming = 0;
	pthread_mutex_unlock(&p->mu);
	gb_run_free(r);
	free(spec);
}

static void *gb_slot_main(void *arg)
{
	gb_slot *s = arg;
	char id[GB_ID_LEN + 1];
	double waited = 0;
	int rc;

	while ((rc = gb_queue_pop_or_wait(s->pool->queue, id, gb_tasks_ready, s->pool->tasks,
					  &waited)) >= 0)
		if (rc == 1)
			gb_tasks_run_one(s->pool->tasks, s);
		else
			gb_slot_take(s, id, waited);
	return NULL;
}

int gb_pool_start(gb_pool *p)
{
	int i;

	for (i = 0; i < p->n; i++) {
		if (pthread_create(&p->slots[i].thread, NULL, gb_slot_main, &p->slots[i]) != 0)
			break;
		p->started++;
	}
	if (p->started == p->n)
		return 0;
	gb_pool_stop(p);
	return -1;
}

void gb_pool_stop(gb_pool *p)
{
	int i;

	/* Running tasks stop through their progress callback, jobs published after this
	 * are born stopped, and the workers settle them all (back to queued) before the
	 * closed queue lets them go. */
	gb_tasks_stop_all(p->tasks, GB_POOL_SHUTDOWN);
	gb_queue_close(p->queue);
	for (i = 0; i < p->started; i++)
		pthread_join(p->slots[i].thread, NULL);
	p->started = 0;
}

void gb_pool_free(gb_pool *p)
{
	int i;

	if (p == NULL)
		return;
	gb_pool_stop(p);
	for (i = 0; i < p->n; i++)
		gb_store_free(p->slots[i].store);
	gb_tasks_free(p->tasks);
	pthread_mutex_destroy(&p->mu);
	free(p->slots);
	free(p);
}
