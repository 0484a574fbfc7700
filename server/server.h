/*
 * server.h: the parts of a running daemon, shared by the HTTP callbacks, the event
 * streams and the serve command that owns them. Everything here is created before the
 * HTTP daemon starts and freed after it stops.
 *
 * Thread model: MHD runs every callback on its one internal polling thread (epoll),
 * which owns `store`; N worker threads own their connections inside `pool`; one ticker
 * thread inside `sse` wakes suspended event streams; the main thread waits for a signal.
 */
#ifndef GB_SERVER_H
#define GB_SERVER_H

#include "server/config.h"
#include "server/metrics.h"
#include "server/queue.h"
#include "server/store.h"
#include "server/worker.h"

struct MHD_Daemon;
typedef struct gb_sse gb_sse;

typedef struct gb_server {
	const gb_config *cfg;        /* validated settings */
	gb_store *store;             /* the HTTP thread's connection */
	gb_queue *queue;             /* ids waiting for a worker */
	gb_pool *pool;               /* the workers and what they run */
	gb_metrics *metrics;         /* counters for /metrics */
	gb_sse *sse;                 /* event streams */
	struct MHD_Daemon *daemon;   /* the HTTP daemon, NULL until started */
	int listen_fd;               /* listening socket handed back by quiesce, else -1 */
	struct gb_conns *conns;      /* open connections and the deadline watchdog (http.c) */
	struct gb_hot *hot;          /* answers of recent cached POSTs (hot.h; NULL: none) */
} gb_server;

/* The progress to show for row: live from the worker while running, else stored. */
static inline double gb_server_progress(gb_server *srv, const gb_row *r)
{
	double p = r->progress;

	if (r->state == GB_STATE_DONE)
		return 1;
	if (r->state == GB_STATE_RUNNING)
		gb_pool_progress(srv->pool, r->id, &p);
	return p;
}

#endif
