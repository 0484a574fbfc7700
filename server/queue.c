/*
 * queue.c: a ring buffer of fixed-size ids under one mutex, with a condvar for the
 * waiting workers. The ring grows by doubling when a forced push (the start-up load)
 * passes its size; removal from the middle shifts the tail, which is O(depth) and only
 * used by DELETE of a queued job. The condvar is also the workers' wait for other work
 * (gb_queue_pop_or), so that one sleep covers both a new id and a task to help with.
 */
#include "server/queue.h"

#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "server/clock.h"

typedef struct gb_qid {
	char id[GB_ID_LEN + 1];
	double t;               /* gb_clock_s when pushed */
} gb_qid;

struct gb_queue {
	pthread_mutex_t mu;     /* guards every field below */
	pthread_cond_t ready;   /* signalled on push and on close */
	gb_qid *ring;           /* size slots */
	size_t size;            /* slots allocated */
	size_t head;            /* index of the oldest id */
	size_t count;           /* ids in the ring */
	size_t limit;           /* count allowed for an unforced push */
	int closed;             /* set by gb_queue_close */
};

gb_queue *gb_queue_new(size_t limit)
{
	gb_queue *q = calloc(1, sizeof *q);

	if (q == NULL)
		return NULL;
	q->limit = limit;
	q->size = 16;
	q->ring = calloc(q->size, sizeof *q->ring);
	if (q->ring == NULL) {
		free(q);
		return NULL;
	}
	pthread_mutex_init(&q->mu, NULL);
	pthread_cond_init(&q->ready, NULL);
	return q;
}

void gb_queue_free(gb_queue *q)
{
	if (q == NULL)
		return;
	pthread_cond_destroy(&q->ready);
	pthread_mutex_destroy(&q->mu);
	free(q->ring);
	free(q);
}

/* Double the ring, unrolling it so that head is 0. Called with mu held. */
static int gb_queue_grow(gb_queue *q)
{
	gb_qid *ring;
	size_t i;

	if (q->size > (size_t)-1 / 2 / sizeof *ring)
		return -1;
	ring = calloc(q->size * 2, sizeof *ring);
	if (ring == NULL)
		return -1;
	for (i = 0; i < q->count; i++)
		ring[i] = q->ring[(q->head + i) % q->size];
	free(q->ring);
	q->ring = ring;
	q->size *= 2;
	q->head = 0;
	return 0;
}

int gb_queue_push(gb_queue *q, const char *id, int force)
{
	int rc = -1;

	pthread_mutex_lock(&q->mu);
	if (q->closed || (!force && q->count >= q->limit))
		goto done;
	if (q->count == q->size && gb_queue_grow(q) != 0)
		goto done;
	memcpy(q->ring[(q->head + q->count) % q->size].id, id, GB_ID_LEN);
	q->ring[(q->head + q->count) % q->size].id[GB_ID_LEN] = '\0';
	q->ring[(q->head + q->count) % q->size].t = gb_clock_s();
	q->count++;
	pthread_cond_signal(&q->ready);
	rc = 0;
done:
	pthread_mutex_unlock(&q->mu);
	return rc;
}

int gb_queue_pop(gb_queue *q, char out[GB_ID_LEN + 1])
{
	return gb_queue_pop_or(q, out, NULL, NULL);
}

int gb_queue_pop_or(gb_queue *q, char out[GB_ID_LEN + 1], int (*ready)(void *ctx),
		    void *ctx)
{
	return gb_queue_pop_or_wait(q, out, ready, ctx, NULL);
}

int gb_queue_pop_or_wait(gb_queue *q, char out[GB_ID_LEN + 1], int (*ready)(void *ctx),
			 void *ctx, double *waited)
{
	int rc;

	pthread_mutex_lock(&q->mu);
	for (;;) {
		if (ready != NULL && ready(ctx)) {
			/* A push may have signalled this thread alone: hand the id on. */
			if (q->count > 0)
				pthread_cond_signal(&q->ready);
			rc = 1;
			break;
		}
		if (q->closed) {
			rc = -1;
			break;
		}
		if (q->count > 0) {
			memcpy(out, q->ring[q->head].id, GB_ID_LEN + 1);
			if (waited != NULL)
				*waited = gb_clock_s() - q->ring[q->head].t;
			q->head = (q->head + 1) % q->size;
			q->count--;
			rc = 0;
			break;
		}
		pthread_cond_wait(&q->ready, &q->mu);
	}
	pthread_mutex_unlock(&q->mu);
	return rc;
}

void gb_queue_wake(gb_queue *q)
{
	pthread_mutex_lock(&q->mu);
	pthread_cond_broadcast(&q->ready);
	pthread_mutex_unlock(&q->mu);
}

int gb_queue_remove(gb_queue *q, const char *id)
{
	size_t i, j;
	int found = 0;

	pthread_mutex_lock(&q->mu);
	for (i = 0; i < q->count && !found; i++)
		found = memcmp(q->ring[(q->head + i) % q->size].id, id, GB_ID_LEN) == 0;
	if (found) {
		for (j = i - 1; j + 1 < q->count; j++)
			q->ring[(q->head + j) % q->size] = q->ring[(q->head + j + 1) % q->size];
		q->count--;
	}
	pthread_mutex_unlock(&q->mu);
	return found;
}

size_t gb_queue_depth(gb_queue *q)
{
	size_t n;

	pthread_mutex_lock(&q->mu);
	n = q->count;
	pthread_mutex_unlock(&q->mu);
	return n;
}

int gb_queue_full(gb_queue *q)
{
	int full;

	pthread_mutex_lock(&q->mu);
	full = q->closed || q->count >= q->limit;
	pthread_mutex_unlock(&q->mu);
	return full;
}

void gb_queue_close(gb_queue *q)
{
	pthread_mutex_lock(&q->mu);
	q->closed = 1;
	pthread_cond_broadcast(&q->ready);
	pthread_mutex_unlock(&q->mu);
}
