/*
 * sse.c: event streams (see sse.h).
 *
 * Each stream is a callback response whose reader runs on MHD's polling thread. When it
 * has nothing to send it suspends its own connection (MHD allows that from a content
 * reader) and returns 0; the ticker thread looks at the suspended streams every 100 ms
 * and resumes those with something new. No thread blocks and none spins.
 *
 * Locking: hub->mu guards the list and every field of every stream. The reader holds it
 * while it fills and while it suspends, so the ticker only sees `suspended` once the
 * suspension happened; the ticker resumes outside the lock (a suspended connection can
 * neither close nor be freed, so the pointer stays valid). Order: hub->mu, then the
 * pool's mutex (through gb_pool_progress); MHD's own lock is taken inside suspend only.
 */
#include "server/sse.h"

#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "server/clock.h"
#include "server/doc.h"
#include "server/http.h"
#include "server/log.h"

#define GB_SSE_TICK_MS 100         /* ticker period and least gap between progress events */
#define GB_SSE_KEEPALIVE_MS 15000  /* comment line after this much silence */
#define GB_SSE_OWNED_MS 1000       /* re-read of a row run outside the daemon (its owner
				    * writes it: no change of the pool tells) */

typedef struct gb_stream {
	struct gb_stream *prev, *next;   /* in the hub's list */
	gb_sse *hub;                     /* owner */
	struct MHD_Connection *conn;     /* the client's connection */
	char id[GB_ID_LEN + 1];          /* the job */
	gb_buf out;                      /* bytes to send */
	size_t off;                      /* of out, sent already */
	int started;                     /* the status event was written */
	int ended;                       /* the end event was written */
	int suspended;                   /* the connection is suspended by this module */
	int linked;                      /* in the hub's list */
	unsigned long seen;              /* pool change counter at the last look */
	double sent;                     /* last progress sent, -1 before any */
	int64_t started_wall;            /* the job's started_at (wall ms), -1 unknown */
	int64_t sent_ms;                 /* when it was sent */
	int64_t wrote_ms;                /* last time anything was handed to MHD */
	int owned;                       /* the row is run outside the daemon (store.h) */
	double owned_progress;           /* ... its stored progress at the last read */
	int64_t read_ms;                 /* ... when it was read */
} gb_stream;

struct gb_sse {
	gb_server *srv;          /* borrowed */
	pthread_mutex_t mu;      /* guards everything below and all streams */
	pthread_cond_t wake;     /* signalled to stop the ticker */
	pthread_t ticker;        /* resumes suspended streams */
	int running;             /* the ticker was started and not joined */
	int closing;             /* shutdown: streams end, none opens */
	gb_stream *head;         /* the streams */
	size_t count;            /* streams in the list */
};

/* Append one event with data (one "data:" line per line of data). */
static void gb_stream_event(gb_stream *s, const char *name, const char *data, size_t len)
{
	const char *end = data + len, *nl;

	gb_buf_printf(&s->out, "event: %s\n", name);
	while (data < end) {
		nl = memchr(data, '\n', (size_t)(end - data));
		if (nl == NULL)
			nl = end;
		gb_buf_puts(&s->out, "data: ");
		gb_buf_add(&s->out, data, (size_t)(nl - data));
		gb_buf_puts(&s->out, "\n");
		data = nl + 1;
	}
	gb_buf_puts(&s->out, "\n");
}

/* Append an event carrying the status document of row (no spec). */
static void gb_stream_status(gb_stream *s, const char *name, const gb_row *row)
{
	double p = gb_server_progress(s->hub->srv, row);
	gb_buf doc;

	gb_buf_init(&doc, 0);
	gb_doc_status(&doc, row, p, 0, 0);
	if (!doc.failed)
		gb_stream_event(s, name, doc.data, doc.len);
	gb_buf_clear(&doc);
	s->sent = p;
}

/* Progress worth sending now? Reads the pool. Called with hub->mu held. */
static int gb_stream_progress_due(gb_stream *s, int64_t now, double *p)
{
	if (s->owned) {
		*p = s->owned_progress;
		return now - s->sent_ms >= GB_SSE_TICK_MS && *p > s->sent;
	}
	return now - s->sent_ms >= GB_SSE_TICK_MS &&
	       gb_pool_progress(s->hub->srv->pool, s->id, p) && *p > s->sent;
}

/*
 * The time members of a progress event: "elapsed_s" since the job started (its stored
 * started_at, so a stream opened late agrees with one opened early) and "eta_s", the
 * time left at the mean rate so far, elapsed (1 - p) / p: null until 1 % is done and a
 * second has passed (an estimate from less says nothing). Progress never goes back
 * (server/tasks.c keeps each task's largest fraction), so neither does elapsed / p.
 * Both are there on every kind's events: null while the start time is not known.
 */
static void gb_stream_eta(const gb_stream *s, gb_buf *b, double p)
{
	double elapsed;

	if (s->started_wall < 0) {
		gb_buf_puts(b, ",\"elapsed_s\":null,\"eta_s\":null");
		return;
	}
	elapsed = (double)(gb_clock_wall_ms() - s->started_wall) / 1000.0;
	if (elapsed < 0)
		elapsed = 0;
	gb_buf_puts(b, ",\"elapsed_s\":");
	gb_buf_double(b, (double)(int64_t)(elapsed * 10 + 0.5) / 10);
	gb_buf_puts(b, ",\"eta_s\":");
	if (p >= 0.01 && elapsed >= 1.0 && p < 1)
		gb_buf_double(b, (double)(int64_t)(elapsed * (1 - p) / p * 10 + 0.5) / 10);
	else
		gb_buf_puts(b, p >= 1 ? "0" : "null");
}

/* Anything to send? The ticker's test; called with hub->mu held. */
static int gb_stream_due(gb_stream *s, int64_t now)
{
	double p;

	return s->hub->closing || gb_pool_changes(s->hub->srv->pool) != s->seen ||
	       (s->owned && now - s->read_ms >= GB_SSE_OWNED_MS) ||
	       gb_stream_progress_due(s, now, &p) || now - s->wrote_ms >= GB_SSE_KEEPALIVE_MS;
}

/* Write what is due into s->out (empty on entry). Called with hub->mu held, on the
 * polling thread, which owns srv->store. */
static void gb_stream_fill(gb_stream *s)
{
	gb_server *srv = s->hub->srv;
	unsigned long changes = gb_pool_changes(srv->pool);
	int64_t now = gb_clock_ms();
	gb_buf tmp;
	gb_row row;
	double p;
	int got = GB_STORE_NONE;

	if (s->hub->closing && s->started)
		return;
	if (!s->started || changes != s->seen ||
	    (s->owned && now - s->read_ms >= GB_SSE_OWNED_MS)) {
		/* Read the counter first: a change after it is seen on the next look. */
		s->seen = changes;
		got = gb_store_get(srv->store, s->id, 0, &row);
		if (got == GB_STORE_ERROR)
			gb_log("events: %s", gb_store_errmsg(srv->store));
		if (got != GB_STORE_OK) {
			s->ended = 1;
			return;
		}
		s->started_wall = row.state == GB_STATE_RUNNING ? gb_clock_parse_ms(row.started_at) : -1;
		s->owned = row.state == GB_STATE_RUNNING && row.owner[0] != '\0';
		s->owned_progress = row.progress;
		s->read_ms = now;
		if (!s->started)
			gb_stream_status(s, "status", &row);
		s->started = 1;
		if (gb_state_final(row.state)) {
			gb_stream_status(s, "end", &row);
			s->ended = 1;
		}
		gb_row_clear(&row);
		if (s->ended)
			return;
	}
	if (gb_stream_progress_due(s, now, &p)) {
		gb_tasks_note note = { "", "", 0, -1 };

		gb_buf_init(&tmp, 0);
		gb_pool_note(srv->pool, s->id, &note);
		gb_buf_puts(&tmp, "{\"progress\":");
		gb_buf_double(&tmp, p);
		gb_doc_note(&tmp, &note);
		gb_stream_eta(s, &tmp, p);
		gb_buf_puts(&tmp, "}");
		if (!tmp.failed)
			gb_stream_event(s, "progress", tmp.data, tmp.len);
		gb_buf_clear(&tmp);
		s->sent = p;
		s->sent_ms = now;
	}
	if (s->out.len == 0 && now - s->wrote_ms >= GB_SSE_KEEPALIVE_MS)
		gb_buf_puts(&s->out, ": keep-alive\n\n");
}

static ssize_t gb_stream_read(void *cls, uint64_t pos, char *buf, size_t max)
{
	gb_stream *s = cls;
	ssize_t n = 0;

	pthread_mutex_lock(&s->hub->mu);
	if (s->off == s->out.len && !s->ended) {
		s->out.len = 0;
		s->off = 0;
		gb_stream_fill(s);
	}
	if (s->off < s->out.len) {
		n = (ssize_t)(s->out.len - s->off < max ? s->out.len - s->off : max);
		memcpy(buf, s->out.data + s->off, (size_t)n);
		s->off += (size_t)n;
		s->wrote_ms = gb_clock_ms();
	} else if (s->ended || s->hub->closing || s->out.failed) {
		n = MHD_CONTENT_READER_END_OF_STREAM;
	} else {
		s->suspended = 1;
		MHD_suspend_connection(s->conn);
	}
	pthread_mutex_unlock(&s->hub->mu);
	return n;
}

/* The response is gone (stream ended or client left): unlink and free. */
static void gb_stream_free(void *cls)
{
	gb_stream *s = cls;
	gb_sse *h = s->hub;

	pthread_mutex_lock(&h->mu);
	if (s->linked) {
		if (s->prev)
			s->prev->next = s->next;
		else
			h->head = s->next;
		if (s->next)
			s->next->prev = s->prev;
		h->count--;
	}
	pthread_mutex_unlock(&h->mu);
	gb_buf_clear(&s->out);
	free(s);
}

/* Take every suspended stream that is due (or all, when closing) off suspension and
 * resume them outside the lock. */
static void gb_sse_resume_due(gb_sse *h)
{
	struct MHD_Connection **conns;
	int64_t now = gb_clock_ms();
	size_t n = 0, i;
	gb_stream *s;

	pthread_mutex_lock(&h->mu);
	conns = h->count ? malloc(h->count * sizeof *conns) : NULL;
	for (s = h->head; s != NULL && conns != NULL; s = s->next)
		if (s->suspended && gb_stream_due(s, now)) {
			s->suspended = 0;
			conns[n++] = s->conn;
		}
	pthread_mutex_unlock(&h->mu);
	for (i = 0; i < n; i++)
		MHD_resume_connection(conns[i]);
	free(conns);
}

static void *gb_sse_main(void *arg)
{
	gb_sse *h = arg;
	struct timespec until;
	int closing;

	do {
		clock_gettime(CLOCK_REALTIME, &until);
		until.tv_nsec += GB_SSE_TICK_MS * 1000000L;
		if (until.tv_nsec >= 1000000000L) {
			until.tv_sec++;
			until.tv_nsec -= 1000000000L;
		}
		pthread_mutex_lock(&h->mu);
		if (!h->closing)
			pthread_cond_timedwait(&h->wake, &h->mu, &until);
		closing = h->closing;
		pthread_mutex_unlock(&h->mu);
		gb_sse_resume_due(h);
	} while (!closing);
	return NULL;
}

gb_sse *gb_sse_new(gb_server *srv)
{
	gb_sse *h = calloc(1, sizeof *h);

	if (h == NULL)
		return NULL;
	h->srv = srv;
	pthread_mutex_init(&h->mu, NULL);
	pthread_cond_init(&h->wake, NULL);
	if (pthread_create(&h->ticker, NULL, gb_sse_main, h) != 0) {
		gb_sse_free(h);
		return NULL;
	}
	h->running = 1;
	return h;
}

void gb_sse_shutdown(gb_sse *h)
{
	pthread_mutex_lock(&h->mu);
	h->closing = 1;
	pthread_cond_broadcast(&h->wake);
	pthread_mutex_unlock(&h->mu);
	if (h->running)
		pthread_join(h->ticker, NULL);
	h->running = 0;
	/* The ticker's last pass resumed everything; catch a stream suspended since. */
	gb_sse_resume_due(h);
}

void gb_sse_free(gb_sse *h)
{
	if (h == NULL)
		return;
	gb_sse_shutdown(h);
	pthread_cond_destroy(&h->wake);
	pthread_mutex_destroy(&h->mu);
	free(h);
}

enum MHD_Result gb_sse_open(gb_server *srv, struct MHD_Connection *c, const char *id,
			    const char *url)
{
	gb_sse *h = srv->sse;
	struct MHD_Response *r;
	gb_stream *s;
	gb_row row;
	int got = gb_store_get(srv->store, id, 0, &row);

	if (got == GB_STORE_NONE)
		return gb_http_problem(srv, c, 404, "not-found", "No such job", url,
				       "no job has this id");
	if (got != GB_STORE_OK)
		return gb_http_problem(srv, c, 500, "store-error", "Store error", url,
				       "the job store could not be read; try again");
	gb_row_clear(&row);
	s = calloc(1, sizeof *s);
	if (s == NULL)
		return gb_http_queue(srv, c, 500, NULL);
	s->hub = h;
	s->conn = c;
	memcpy(s->id, id, sizeof s->id);
	gb_buf_init(&s->out, 1u << 20);
	s->sent = -1;
	s->started_wall = -1;
	s->wrote_ms = gb_clock_ms();
	r = MHD_create_response_from_callback(MHD_SIZE_UNKNOWN, 16384, gb_stream_read, s,
					      gb_stream_free);
	if (r == NULL) {
		free(s);
		return gb_http_queue(srv, c, 500, NULL);
	}
	pthread_mutex_lock(&h->mu);
	if (h->closing) {
		pthread_mutex_unlock(&h->mu);
		MHD_destroy_response(r);  /* frees s (not linked) through gb_stream_free */
		return gb_http_problem(srv, c, 503, "shutting-down", "Shutting down", url,
				       "the server is stopping");
	}
	s->next = h->head;
	if (h->head)
		h->head->prev = s;
	h->head = s;
	h->count++;
	s->linked = 1;
	pthread_mutex_unlock(&h->mu);
	MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE, "text/event-stream");
	MHD_add_response_header(r, MHD_HTTP_HEADER_CACHE_CONTROL, "no-cache");
	MHD_add_response_header(r, "X-Accel-Buffering", "no");
	return gb_http_queue(srv, c, 200, r);
}
