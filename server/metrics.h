/*
 * metrics.h: the counters behind GET /metrics (Prometheus text format 0.0.4). Counters
 * are C11 atomics, bumped from the HTTP thread and the workers without a lock; gauges
 * (queue depth, jobs by state, workers, running tasks) and the task counter, which the
 * scheduler keeps, are read at scrape time and passed in.
 */
#ifndef GB_METRICS_H
#define GB_METRICS_H

#include <stdatomic.h>

#include "server/buf.h"
#include "server/store.h"

#define GB_HTTP_CODES 600  /* status codes 0..599 are counted */
#define GB_METRICS_BUCKETS 13 /* histogram buckets (le bounds, seconds), +Inf last */
#define GB_METRICS_KINDS 8    /* kinds of gb_job_kinds, then "other" */

/* A histogram: counts per bucket (not cumulative: render sums them), sum, count. */
typedef struct gb_histogram {
	atomic_ulong bucket[GB_METRICS_BUCKETS];
	atomic_ullong sum_us;
	atomic_ulong count;
} gb_histogram;

typedef struct gb_metrics {
	atomic_ulong cache_hits;                   /* POSTs answered from the store */
	atomic_ulong submitted;                    /* POSTs that queued a job */
	atomic_ulong completed[GB_STATE_COUNT];    /* runs ended, by final state */
	atomic_ulong http[GB_HTTP_CODES];          /* responses sent, by status code */
	atomic_ullong duration_us;                 /* wall time of ended runs, microseconds */
	atomic_ulong duration_count;               /* ended runs */
	gb_histogram run_by_kind[GB_METRICS_KINDS]; /* wall time of ended runs, by kind */
	gb_histogram queue_wait;                   /* queued -> claimed by a worker */
} gb_metrics;

/* All counters zero. Caller owns storage. */
void gb_metrics_init(gb_metrics *m);
void gb_metrics_http(gb_metrics *m, unsigned code);
/* A job ended in state st after seconds of wall time (< 0: it never ran, as a queued job
 * cancelled, and is not counted in the duration). */
void gb_metrics_completed(gb_metrics *m, gb_state st, double seconds);
/* A run of kind (gb_job_kinds name; anything else counts as "other") ended after
 * seconds: the histogram of job time by kind. */
void gb_metrics_run_time(gb_metrics *m, const char *kind, double seconds);
/* A job waited seconds in the queue before a worker claimed it. */
void gb_metrics_queue_wait(gb_metrics *m, double seconds);
/* The gauges and counters read at scrape time from elsewhere. */
typedef struct gb_metrics_now {
	size_t queue_depth;                  /* ids in the in-memory queue */
	long long jobs[GB_STATE_COUNT];      /* rows in the store, by state */
	int workers;                         /* worker threads */
	size_t tasks_running;                /* tasks being run now */
	unsigned long tasks_completed;       /* tasks that succeeded since start */
} gb_metrics_now;

/* Append the whole exposition to b. 0, or -1 on ENOMEM. */
int gb_metrics_render(gb_metrics *m, gb_buf *b, const gb_metrics_now *now);

#endif
