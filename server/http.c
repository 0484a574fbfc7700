/*
 * http.c: the MHD daemon and the request lifecycle (see http.h).
 *
 * MHD calls the access handler first with the headers (the request state is made and
 * an oversized Content-Length is answered 413 at once), then once per chunk of body
 * (stored up to max_body; past it the rest is counted and dropped, and a body of more
 * than GB_DRAIN_MAX bytes closes the connection), then with no data: the route runs.
 * The daemon runs one internal polling thread over epoll with suspend/resume (event
 * streams suspend while they have nothing to send), an explicit connection limit and
 * an idle timeout.
 */
#include "server/http.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "server/doc.h"
#include "server/log.h"
#include "server/routes.h"

/* Past this many bytes of an oversized body, stop draining and close the connection. */
#define GB_DRAIN_MAX (64u << 20)

void gb_http_cors(struct MHD_Response *r)
{
	MHD_add_response_header(r, "Access-Control-Allow-Origin", "*");
	MHD_add_response_header(r, "Access-Control-Expose-Headers",
				"Location, ETag, Retry-After");
}

struct MHD_Response *gb_http_response(const char *ctype, char *body, size_t len)
{
	struct MHD_Response *r;

	if (body == NULL)
		r = MHD_create_response_from_buffer(0, (void *)"", MHD_RESPMEM_PERSISTENT);
	else
		r = MHD_create_response_from_buffer(len, body, MHD_RESPMEM_MUST_FREE);
	if (r == NULL) {
		free(body);
		return NULL;
	}
	if (ctype != NULL)
		MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE, ctype);
	return r;
}

struct MHD_Response *gb_http_response_buf(const char *ctype, gb_buf *b)
{
	char *body;
	size_t len;

	if (b->failed) {
		gb_buf_clear(b);
		return NULL;
	}
	body = gb_buf_steal(b, &len);
	return body ? gb_http_response(ctype, body, len) : NULL;
}

struct MHD_Response *gb_http_response_problem(const gb_problem *p, const char *instance,
					      const char *key, const char *value)
{
	char *text = gb_doc_problem(p, instance, key, value);

	return text ? gb_http_response("application/problem+json", text, strlen(text)) : NULL;
}

enum MHD_Result gb_http_queue(gb_server *srv, struct MHD_Connection *c, unsigned status,
			      struct MHD_Response *r)
{
	enum MHD_Result rc;

	if (r == NULL) {
		gb_log("out of memory answering a request; closing the connection");
		return MHD_NO;
	}
	gb_http_cors(r);
	rc = MHD_queue_response(c, status, r);
	MHD_destroy_response(r);
	if (rc == MHD_YES)
		gb_metrics_http(srv->metrics, status);
	return rc;
}

enum MHD_Result gb_http_problem(gb_server *srv, struct MHD_Connection *c, int status,
				const char *type, const char *title, const char *instance,
				const char *fmt, ...)
{
	gb_problem p;
	va_list ap;

	memset(&p, 0, sizeof p);
	gb_problem_set(&p, status, type, title, NULL, "%s", "");
	va_start(ap, fmt);
	vsnprintf(p.detail, sizeof p.detail, fmt, ap);
	va_end(ap);
	return gb_http_queue(srv, c, (unsigned)status, gb_http_response_problem(&p, instance, NULL, NULL));
}

int gb_http_etag_matches(struct MHD_Connection *c, const char *etag)
{
	const char *v = MHD_lookup_connection_value(c, MHD_HEADER_KIND,
						    MHD_HTTP_HEADER_IF_NONE_MATCH);
	size_t n = strlen(etag), k;

	while (v != NULL && *v != '\0') {
		while (*v == ' ' || *v == '\t' || *v == ',')
			v++;
		if (*v == '*')
			return 1;
		if (strncmp(v, "W/", 2) == 0)
			v += 2;
		k = strcspn(v, ",");
		while (k > 0 && (v[k - 1] == ' ' || v[k - 1] == '\t'))
			k--;
		if (k == n && strncmp(v, etag, n) == 0)
			return 1;
		v += strcspn(v, ",");
	}
	return 0;
}

/* 1 when the Content-Length header announces more than max bytes. */
static int gb_http_too_long(struct MHD_Connection *c, size_t max)
{
	const char *v = MHD_lookup_connection_value(c, MHD_HEADER_KIND,
						    MHD_HTTP_HEADER_CONTENT_LENGTH);
	unsigned long long n = 0;
	const char *p;

	if (v == NULL)
		return 0;
	for (p = v; *p >= '0' && *p <= '9'; p++) {
		if (n > (~0ULL - 9) / 10)
			return 1;
		n = n * 10 + (unsigned)(*p - '0');
	}
	return n > max;
}

static enum MHD_Result gb_http_too_large(gb_server *srv, struct MHD_Connection *c,
					 const char *url)
{
	return gb_http_problem(srv, c, 413, "payload-too-large", "Request body too large", url,
			       "the body exceeds the limit of %zu bytes", srv->cfg->max_body);
}

static enum MHD_Result gb_http_access(void *cls, struct MHD_Connection *c, const char *url,
				      const char *method, const char *version,
				      const char *data, size_t *data_size, void **ctx)
{
	gb_server *srv = cls;
	gb_req *req = *ctx;
	size_t n = *data_size;

	if (req == NULL) {
		req = calloc(1, sizeof *req);
		if (req == NULL)
			return MHD_NO;
		gb_buf_init(&req->body, srv->cfg->max_body);
		*ctx = req;
		if (gb_http_too_long(c, srv->cfg->max_body)) {
			req->too_large = 1;
			return gb_http_too_large(srv, c, url);
		}
		return MHD_YES;
	}
	if (n > 0) {
		req->received += n;
		*data_size = 0;
		if (req->received > srv->cfg->max_body) {
			req->too_large = 1;
			gb_buf_clear(&req->body);
		} else if (!req->oom && gb_buf_add(&req->body, data, n) != 0) {
			req->oom = 1;
		}
		return req->received > GB_DRAIN_MAX ? MHD_NO : MHD_YES;
	}
	if (req->too_large)
		return gb_http_too_large(srv, c, url);
	if (req->oom)
		return gb_http_problem(srv, c, 503, "out-of-memory", "Server out of memory", url,
				       "the request body could not be stored");
	return gb_routes_dispatch(srv, c, url, method, req);
}

static void gb_http_completed(void *cls, struct MHD_Connection *c, void **ctx,
			      enum MHD_RequestTerminationCode toe)
{
	gb_req *req = *ctx;

	if (req == NULL)
		return;
	gb_buf_clear(&req->body);
	free(req);
	*ctx = NULL;
}

static void gb_http_log(void *cls, const char *fmt, va_list ap)
{
	char line[512];
	size_t n;

	vsnprintf(line, sizeof line, fmt, ap);
	n = strlen(line);
	while (n > 0 && line[n - 1] == '\n')
		line[--n] = '\0';
	gb_log("http: %s", line);
}

int gb_http_start(gb_server *srv, char *err, size_t errsize)
{
	unsigned flags = MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_EPOLL |
			 MHD_ALLOW_SUSPEND_RESUME | MHD_USE_ERROR_LOG;

	if (srv->cfg->ipv6)
		flags |= MHD_USE_IPv6;
	srv->daemon = MHD_start_daemon(
		flags, (uint16_t)srv->cfg->port, NULL, NULL, gb_http_access, srv,
		MHD_OPTION_EXTERNAL_LOGGER, gb_http_log, srv,
		MHD_OPTION_SOCK_ADDR, (const struct sockaddr *)&srv->cfg->addr,
		MHD_OPTION_CONNECTION_LIMIT, srv->cfg->max_connections,
		MHD_OPTION_CONNECTION_TIMEOUT, srv->cfg->timeout,
		MHD_OPTION_NOTIFY_COMPLETED, gb_http_completed, srv,
		MHD_OPTION_END);
	if (srv->daemon == NULL) {
		snprintf(err, errsize, "cannot listen on %s port %u (in use, or not an address "
			 "of this host?)", srv->cfg->bind, srv->cfg->port);
		return -1;
	}
	return 0;
}

unsigned gb_http_port(gb_server *srv)
{
	const union MHD_DaemonInfo *info =
		MHD_get_daemon_info(srv->daemon, MHD_DAEMON_INFO_BIND_PORT);

	return info ? info->port : srv->cfg->port;
}

void gb_http_quiesce(gb_server *srv)
{
	if (srv->daemon != NULL && srv->listen_fd < 0)
		srv->listen_fd = (int)MHD_quiesce_daemon(srv->daemon);
}

void gb_http_stop(gb_server *srv)
{
	if (srv->daemon != NULL)
		MHD_stop_daemon(srv->daemon);
	srv->daemon = NULL;
	/* After quiesce the listening socket is ours to close, once the daemon is gone. */
	if (srv->listen_fd >= 0)
		close(srv->listen_fd);
	srv->listen_fd = -1;
}
