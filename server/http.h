/*
 * http.h: the libmicrohttpd daemon and the plumbing every route shares: the request
 * lifecycle (body collected up to the size limit), the checks every request passes before
 * a route runs (a request target that decodes cleanly, one Host that names this server,
 * one Content-Length, an Origin that is this page's own or allowed), responses with the
 * CORS headers and counted in the metrics, problems, and the deadline of a request's
 * arrival (a watchdog closes connections that trickle).
 *
 * Everything here except start/port/quiesce/stop runs on MHD's polling thread. No
 * handler computes: a job is queued for a worker, never run in a callback.
 */
#ifndef GB_HTTP_H
#define GB_HTTP_H

#include <stddef.h>

#include <microhttpd.h>

#include "api/api.h"
#include "server/buf.h"
#include "server/server.h"

/* State of one request, from its headers to its completion. */
typedef struct gb_req {
	gb_buf body;        /* the body, capped at max_body */
	size_t received;    /* body bytes seen, stored or not */
	int too_large;      /* the body passed max_body (the rest is drained unstored) */
	int oom;            /* the body could not be stored for want of memory */
	int started;        /* the access handler has seen the headers */
	int answered;       /* a problem was queued from the headers alone */
	const char *bad_uri; /* why the raw request target does not decode cleanly, or NULL */
	char rid[17];       /* request id (X-Request-Id of the response, the access log) */
	char method[16];    /* for the access log */
	char path[256];     /* the request target, cut to fit */
	char job[65];       /* the job the request named or created ("" for none) */
	unsigned status;    /* status queued (0: none yet) */
	double t0;          /* gb_clock_s when the request's target arrived */
} gb_req;

/* Start the daemon on srv->cfg's address. 0, or -1 with a message. */
int gb_http_start(gb_server *srv, char *err, size_t errsize);
/* The port actually bound (what --port 0 got). */
unsigned gb_http_port(gb_server *srv);
/* Stop accepting connections; the ones open go on. */
void gb_http_quiesce(gb_server *srv);
/* The job id (64 hex) that the request being handled is about, for its access log
 * line. Only on MHD's thread, inside a route. */
void gb_http_note_job(const char *id);
/* Stop the daemon (every suspended connection must have been resumed). */
void gb_http_stop(gb_server *srv);

/* A response of body (malloc'd, taken over; NULL for none) with content type ctype
 * (NULL for none). NULL on ENOMEM (body is then freed). */
struct MHD_Response *gb_http_response(const char *ctype, char *body, size_t len);
/* The same from a buffer, which is emptied. NULL if b->failed or on ENOMEM. */
struct MHD_Response *gb_http_response_buf(const char *ctype, gb_buf *b);
/* A problem+json response, with one more member key: value when key != NULL. */
struct MHD_Response *gb_http_response_problem(const gb_problem *p, const char *instance,
					      const char *key, const char *value);
/* Add the CORS headers, queue r with status, release r, count it. r may be NULL (out of
 * memory): the connection is then closed. */
enum MHD_Result gb_http_queue(gb_server *srv, struct MHD_Connection *c, unsigned status,
			      struct MHD_Response *r);
/* Queue a problem built from its parts. */
enum MHD_Result gb_http_problem(gb_server *srv, struct MHD_Connection *c, int status,
				const char *type, const char *title, const char *instance,
				const char *fmt, ...) __attribute__((format(printf, 7, 8)));
/*
 * Add the CORS headers to r when the request comes from a browser page of an origin that
 * --allow-origin names (or "*"): Access-Control-Allow-Origin echoing it, Vary: Origin.
 * Same-origin pages need none, and foreign ones are refused before any route runs.
 */
void gb_http_cors(gb_server *srv, struct MHD_Connection *c, struct MHD_Response *r);
/* 1 when --allow-origin lets origin (the Origin header's value) use the API. */
int gb_http_origin_allowed(gb_server *srv, const char *origin);
/* 1 when the request's If-None-Match header lists etag (weak comparison) or "*". */
int gb_http_etag_matches(struct MHD_Connection *c, const char *etag);

#endif
