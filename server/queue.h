/*
 * queue.h: the bounded FIFO of job ids that feeds the workers.
 *
 * The queue is only a schedule: the store is the truth. An id may therefore sit here for
 * a job that was cancelled meanwhile; the worker's claim (a conditional UPDATE) finds the
 * row no longer queued and skips it. The limit is checked by gb_queue_full before a row
 * is inserted, so that a 503 leaves nothing behind; the push after the insert is forced.
 *
 * Thread-safety: every function may be called from any thread.
 */
#ifndef GB_QUEUE_H
#define GB_QUEUE_H

#include <stddef.h>

#include "server/hash.h"

typedef struct gb_queue gb_queue;

/* An empty, open queue holding at most limit ids (unless forced). NULL on ENOMEM. */
gb_queue *gb_queue_new(size_t limit);
/* NULL is a no-op. No thread may be waiting in gb_queue_pop. */
void gb_queue_free(gb_queue *q);

/* Append id. 0 on success; -1 when full (and !force), closed, or out of memory. */
int gb_queue_push(gb_queue *q, const char *id, int force);
/* Wait for the oldest id and take it into out. 0, or -1 once the queue is closed. */
int gb_queue_pop(gb_queue *q, char out[GB_ID_LEN + 1]);
/*
 * The workers' one place to sleep: wait until ready(ctx) is true (return 1, out
 * untouched), an id is there (0, as gb_queue_pop) or the queue is closed (-1). ready is
 * asked first, so other work (tasks of running jobs) goes before a new id, even after
 * close. It is called with the queue's lock held, on entry and after every push and
 * gb_queue_wake, so it must not call into this queue. NULL: never ready.
 */
int gb_queue_pop_or(gb_queue *q, char out[GB_ID_LEN + 1], int (*ready)(void *ctx),
		    void *ctx);
/* The same; when an id is popped, *waited (if not NULL) is how long it was queued, in
 * seconds. */
int gb_queue_pop_or_wait(gb_queue *q, char out[GB_ID_LEN + 1], int (*ready)(void *ctx),
			 void *ctx, double *waited);
/* Make every waiting gb_queue_pop_or ask its ready again (other work has appeared). */
void gb_queue_wake(gb_queue *q);
/* Remove id if present. 1 if it was there, else 0. */
int gb_queue_remove(gb_queue *q, const char *id);
/* Ids waiting. */
size_t gb_queue_depth(gb_queue *q);
/* 1 when a push without force would be refused. */
int gb_queue_full(gb_queue *q);
/* Refuse pushes and wake every waiting pop (which then returns -1). */
void gb_queue_close(gb_queue *q);

#endif
