/*
 * sse.h: GET /v1/jobs/{id}/events, progress as Server-Sent Events.
 *
 * A stream sends `event: status` (the status document without spec), then
 * `event: progress` ({"progress":x}) when the fraction changes, at most every 100 ms,
 * then `event: end` (the final status document) and closes; `: keep-alive` comments
 * every 15 s in between. The polling thread is never blocked: a stream with nothing to
 * send suspends its connection, and a ticker thread resumes it (every 100 ms at most)
 * once there is something (a change in the pool's counter, new progress, a keep-alive
 * due, or shutdown).
 */
#ifndef GB_SSE_H
#define GB_SSE_H

#include <microhttpd.h>

#include "server/server.h"

/* The hub of streams of srv, with its ticker thread running. NULL on failure. */
gb_sse *gb_sse_new(gb_server *srv);
/* End every stream: resume each suspended one, which then closes; stop the ticker.
 * After this returns no connection is suspended by this module. Idempotent. */
void gb_sse_shutdown(gb_sse *h);
/* Shut down, then free. NULL is a no-op. The daemon must be stopped already. */
void gb_sse_free(gb_sse *h);

/* Answer a request for the events of job id (the caller checked the id is known). */
enum MHD_Result gb_sse_open(gb_server *srv, struct MHD_Connection *c, const char *id,
			    const char *url);

#endif
