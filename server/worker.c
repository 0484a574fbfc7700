/*
 * worker.c: the worker threads (see worker.h). One mutex guards the registry of slots;
 * the progress callback takes it for a few instructions every few milliseconds, which is
 * noise beside the numerics. The numerics themselves run without any lock held.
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
#include "server/log.h"
#include "server/store.h"

typedef struct gb_slot {
	struct gb_pool *pool;      /* owner */
	pthread_t thread;          /* the worker */
	gb_store *store;           /* its own connection */
	char id[GB_ID_LEN + 1];    /* job being run; valid while busy */
	int busy;                  /* a job is claimed or being claimed */
	int cancel;                /* DELETE asked this job to stop */
	double progress;           /* last fraction reported by core */
} gb_slot;

struct gb_pool {
	pthread_mutex_t mu;        /* guards the slots' id/busy/cancel/progress, stopping */
	gb_queue *queue;           /* borrowed: where ids come from */
	gb_metrics *metrics;       /* borrowed */
	gb_slot *slots;            /* n slots */
	int n;                     /* workers */
	int started;               /* threads running (0 before start, after stop) */
	int stopping;              /* set by stop: callbacks return non-zero */
	atomic_ulong changes;      /* bumped on every state change */
};

gb_pool *gb_pool_new(const char *path, int n, gb_queue *q, gb_metrics *m,
		     char *err, size_t errsize)
{
	gb_pool *p = calloc(1, sizeof *p);
	int i;

	if (p == NULL || (p->slots = calloc((size_t)n, sizeof *p->slots)) == NULL) {
		snprintf(err, errsize, "out of memory");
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

/* The slot running id, or NULL. Called with mu held. */
static gb_slot *gb_pool_find(gb_pool *p, const char *id)
{
	int i;

	for (i = 0; i < p->n; i++)
		if (p->slots[i].busy && strcmp(p->slots[i].id, id) == 0)
			return &p->slots[i];
	return NULL;
}

int gb_pool_progress(gb_pool *p, const char *id, double *progress)
{
	gb_slot *s;

	pthread_mutex_lock(&p->mu);
	s = gb_pool_find(p, id);
	if (s != NULL)
		*progress = s->progress;
	pthread_mutex_unlock(&p->mu);
	return s != NULL;
}

int gb_pool_cancel(gb_pool *p, const char *id)
{
	gb_slot *s;

	pthread_mutex_lock(&p->mu);
	s = gb_pool_find(p, id);
	if (s != NULL)
		s->cancel = 1;
	pthread_mutex_unlock(&p->mu);
	return s != NULL;
}

/* The gb_progress_fn of every run: record, and ask to stop when cancelled. */
static int gb_slot_progress(double fraction, void *ctx)
{
	gb_slot *s = ctx;
	int stop;

	pthread_mutex_lock(&s->pool->mu);
	if (fraction >= 0 && fraction <= 1)
		s->progress = fraction;
	stop = s->cancel || s->pool->stopping;
	pthread_mutex_unlock(&s->pool->mu);
	return stop;
}

/* Write the end of a run; retried, since a lost write leaves the row running until
 * the next start. */
static void gb_slot_finish(gb_slot *s, gb_state st, const char *result, size_t len,
			   const char *error)
{
	struct timespec pause = { 0, 100 * 1000 * 1000 };
	int rc = GB_STORE_ERROR, i;
	double progress;

	pthread_mutex_lock(&s->pool->mu);
	progress = s->progress;
	pthread_mutex_unlock(&s->pool->mu);

	for (i = 0; i < 3 && rc == GB_STORE_ERROR; i++) {
		if (i > 0)
			nanosleep(&pause, NULL);
		rc = st == GB_STATE_QUEUED ? gb_store_requeue(s->store, s->id)
					   : gb_store_finish(s->store, s->id, st, result, len, error,
							     progress);
	}
	if (rc == GB_STORE_ERROR)
		gb_log("job %.12s: cannot store its end (%s): %s", s->id, gb_state_str(st),
		       gb_store_errmsg(s->store));
}

/* Run the parsed job of slot s and record its end. */
static void gb_slot_execute(gb_slot *s, const gb_job *job)
{
	char instance[16 + GB_ID_LEN], *result = NULL, *error = NULL;
	gb_problem prob = { 0 };
	gb_state end = GB_STATE_FAILED;
	double t0 = gb_clock_s(), dt;
	size_t len = 0;
	gb_status rc;
	int cancel, stopping;

	snprintf(instance, sizeof instance, "/v1/jobs/%s", s->id);
	rc = gb_job_run(job, gb_slot_progress, s, &result, &len, &prob);
	dt = gb_clock_s() - t0;
	pthread_mutex_lock(&s->pool->mu);
	cancel = s->cancel;
	stopping = s->pool->stopping;
	pthread_mutex_unlock(&s->pool->mu);
	if (rc == GB_OK && result != NULL) {
		end = GB_STATE_DONE;
	} else if (rc == GB_ECANCELED && (cancel || stopping)) {
		end = cancel ? GB_STATE_CANCELLED : GB_STATE_QUEUED;
		if (cancel)
			gb_problem_set(&prob, 409, "cancelled", NULL, NULL,
				       "the job was cancelled by DELETE %s while running",
				       instance);
	} else if (rc == GB_OK) {
		gb_problem_set(&prob, 500, "job-failed", NULL, NULL, "the run gave no result");
	}
	if (end == GB_STATE_FAILED || end == GB_STATE_CANCELLED)
		error = gb_problem_json(&prob, instance);
	gb_slot_finish(s, end, result, len, error);
	if (end != GB_STATE_QUEUED)
		gb_metrics_completed(s->pool->metrics, end, dt);
	gb_log("job %.12s: %s after %.3f s%s%s", s->id, end == GB_STATE_QUEUED ?
	       "interrupted by shutdown, back to queued" : gb_state_str(end), dt,
	       end == GB_STATE_FAILED ? ": " : "", end == GB_STATE_FAILED ? prob.detail : "");
	free(result);
	free(error);
}

/* Claim id, run it, record the end. */
static void gb_slot_take(gb_slot *s, const char *id)
{
	char *spec = NULL, *error = NULL, check[GB_ID_LEN + 1];
	gb_problem prob = { 0 };
	gb_job *job = NULL;
	int attempts = 0, rc;

	pthread_mutex_lock(&s->pool->mu);
	memcpy(s->id, id, sizeof s->id);
	s->busy = 1;
	s->cancel = 0;
	s->progress = 0;
	pthread_mutex_unlock(&s->pool->mu);
	rc = gb_store_claim(s->store, id, &spec, &attempts);
	if (rc != GB_STORE_OK) {
		if (rc == GB_STORE_ERROR)
			gb_log("job %.12s: cannot claim: %s", id, gb_store_errmsg(s->store));
		goto done;
	}
	gb_pool_touch(s->pool);
	job = gb_job_parse(spec, strlen(spec), &prob);
	if (job != NULL && (gb_job_id_get(job, check) != 0 || strcmp(check, id) != 0)) {
		/* The stored spec hashes to another id: written by another core version. */
		gb_problem_set(&prob, 500, "job-failed", NULL, NULL, "the stored spec does not "
			       "hash to this job's id under core %s; submit it again",
			       gb_core_version());
		gb_job_free(job);
		job = NULL;
	}
	if (job == NULL) {
		error = gb_problem_json(&prob, NULL);
		gb_slot_finish(s, GB_STATE_FAILED, NULL, 0, error);
		gb_metrics_completed(s->pool->metrics, GB_STATE_FAILED, 0);
		goto done;
	}
	gb_log("job %.12s: running (attempt %d)", id, attempts);
	gb_slot_execute(s, job);
done:
	pthread_mutex_lock(&s->pool->mu);
	s->busy = 0;
	pthread_mutex_unlock(&s->pool->mu);
	gb_pool_touch(s->pool);
	gb_job_free(job);
	free(spec);
	free(error);
}

static void *gb_slot_main(void *arg)
{
	gb_slot *s = arg;
	char id[GB_ID_LEN + 1];

	while (gb_queue_pop(s->pool->queue, id) == 0)
		gb_slot_take(s, id);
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

	pthread_mutex_lock(&p->mu);
	p->stopping = 1;
	pthread_mutex_unlock(&p->mu);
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
	pthread_mutex_destroy(&p->mu);
	free(p->slots);
	free(p);
}
