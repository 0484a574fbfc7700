/*
 * log.h: diagnostics on stderr, one line each. stdout is kept for what programs read:
 * the "listening on" line of serve and the bytes of run.
 *
 * Two formats (gimbal serve --log-format, GIMBAL_LOG_FORMAT):
 *   text  "<time> gimbal: <message>" (a job's lines start "job <first 12 of its id>: ")
 *   json  one JSON object a line, for journald and log collectors:
 *         {"time":"<RFC 3339>","level":"info","msg":"...","job":"<id>","request":"<id>"}
 *         ("job" and "request" only where the line is about one), and one line per HTTP
 *         request when it completes: "msg":"request", "method", "path", "status" (0 when
 *         the connection closed without a response), "ms", "request" (its X-Request-Id),
 *         and "job" when the request named or created a job.
 * Thread-safe (one fprintf per line, which stdio locks).
 */
#ifndef GB_LOG_H
#define GB_LOG_H

/* 1: json lines from now on (set once at start, before any thread). */
void gb_log_set_json(int on);
int gb_log_json(void);

void gb_log(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
/* A line about job id (64 hex digits). */
void gb_log_job(const char *id, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* The access line of one request (json format only; text prints nothing). job may be
 * NULL or "". */
void gb_log_request(const char *rid, const char *job, const char *method, const char *path,
		    unsigned status, double ms);

#endif
