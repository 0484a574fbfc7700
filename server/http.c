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

#include <arpa/inet.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "server/doc.h"
#include "server/log.h"
#include "server/routes.h"

/* Past this many bytes of an oversized body, stop draining and close the connection. */
#define GB_DRAIN_MAX (64u << 20)

/* 1 when the comma-separated list holds item (case-insensitive, n bytes of item). */
static int gb_list_has(const char *list, const char *item, size_t n)
{
	const char *p = list;

	while (*p != '\0') {
		size_t k = strcspn(p, ",");

		if (k == n && strncasecmp(p, item, n) == 0)
			return 1;
		p += k;
		if (*p == ',')
			p++;
	}
	return 0;
}

int gb_http_origin_allowed(gb_server *srv, const char *origin)
{
	const char *list = srv->cfg->allow_origin;

	return strcmp(list, "*") == 0 || gb_list_has(list, origin, strlen(origin));
}

void gb_http_cors(gb_server *srv, struct MHD_Connection *c, struct MHD_Response *r)
{
	const char *o = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Origin");

	MHD_add_response_header(r, "Vary", "Origin");
	if (o == NULL || !gb_http_origin_allowed(srv, o))
		return;
	MHD_add_response_header(r, "Access-Control-Allow-Origin", o);
	MHD_add_response_header(r, "Access-Control-Expose-Headers",
				"Location, ETag, Retry-After");
}

/* --- open connections and the deadline of a request's arrival ----------------------- */

typedef struct gb_conn {
	struct gb_conn *prev, *next;
	int fd;              /* its socket */
	double t0;           /* when the current request began to arrive (or the last ended) */
	int busy;            /* a response is queued or being sent (no deadline then) */
	int active;          /* a request's head has arrived and the request is not over */
	int closed;          /* its socket was shut (the watchdog, or to make room) */
	struct sockaddr_storage addr; /* the client's address (family 0: unknown) */
} gb_conn;

struct gb_conns {
	pthread_mutex_t mu;
	pthread_cond_t cv;
	pthread_t thread;
	int stop;
	gb_conn head;        /* list sentinel */
	double deadline;     /* seconds */
	unsigned per_client; /* connections one address may hold */
	unsigned high;       /* open connections from which an idle one is closed for room */
};

static double gb_mono(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static gb_conn *gb_conn_of(struct MHD_Connection *c)
{
	const union MHD_ConnectionInfo *i =
		MHD_get_connection_info(c, MHD_CONNECTION_INFO_SOCKET_CONTEXT);

	return i != NULL ? i->socket_context : NULL;
}

static void gb_conn_set_busy(gb_server *srv, struct MHD_Connection *c, int busy)
{
	gb_conn *k = gb_conn_of(c);

	if (k == NULL || srv->conns == NULL)
		return;
	pthread_mutex_lock(&srv->conns->mu);
	k->busy = busy;
	if (!busy) {
		k->t0 = gb_mono();
		k->active = 0;      /* the request is over */
	}
	pthread_mutex_unlock(&srv->conns->mu);
}

/* A request's head has arrived on c: from now to its end c is not closed for room. */
static void gb_conn_set_active(gb_server *srv, struct MHD_Connection *c)
{
	gb_conn *k = gb_conn_of(c);

	if (k == NULL || srv->conns == NULL)
		return;
	pthread_mutex_lock(&srv->conns->mu);
	k->active = 1;
	pthread_mutex_unlock(&srv->conns->mu);
}

/* 1 when a and b are the same IP address (ports aside). */
static int gb_same_ip(const struct sockaddr_storage *a, const struct sockaddr_storage *b)
{
	if (a->ss_family != b->ss_family)
		return 0;
	if (a->ss_family == AF_INET)
		return memcmp(&((const struct sockaddr_in *)a)->sin_addr,
			      &((const struct sockaddr_in *)b)->sin_addr, sizeof(struct in_addr)) == 0;
	if (a->ss_family == AF_INET6)
		return memcmp(&((const struct sockaddr_in6 *)a)->sin6_addr,
			      &((const struct sockaddr_in6 *)b)->sin6_addr,
			      sizeof(struct in6_addr)) == 0;
	return 0;
}

/*
 * Room for the new connection n (listed, under cs->mu). A connection that is idle (no
 * request's head has arrived since its last response: a keep-alive connection waiting,
 * or a head still trickling in) holds its place only while nobody needs it:
 * - past per_client connections of n's address, that address's longest idle one is
 *   closed, and when it has none (all carry requests) n itself is;
 * - from high open connections on, the longest idle one of any address is closed, so
 *   the last connections of the total stay free for a newcomer.
 * A connection whose request is in progress (its head in: its body arriving, its route
 * running, its response or event stream being sent) is never closed for room. All
 * local clients share 127.0.0.1; this is what tells them apart: one holding many idle
 * connections gives them up to the others' new ones.
 */
static void gb_conns_room(struct gb_conns *cs, gb_conn *n)
{
	gb_conn *k, *idle_ip = NULL, *idle_any = NULL, *victim = NULL;
	unsigned total = 0, mine = 0;

	for (k = cs->head.next; k != &cs->head; k = k->next) {
		int same;

		if (k == n || k->closed)
			continue;
		same = gb_same_ip(&k->addr, &n->addr);
		total++;
		mine += same;
		if (k->active || k->busy || k->fd < 0)
			continue;
		if (idle_any == NULL || k->t0 < idle_any->t0)
			idle_any = k;
		if (same && (idle_ip == NULL || k->t0 < idle_ip->t0))
			idle_ip = k;
	}
	if (mine + 1 > cs->per_client)
		victim = idle_ip != NULL ? idle_ip : n;
	else if (total + 1 >= cs->high)
		victim = idle_any;
	if (victim == NULL || victim->fd < 0)
		return;
	shutdown(victim->fd, SHUT_RDWR);
	victim->closed = 1;
	if (victim == n)
		gb_log("refused a connection: its address holds %u connections with requests in "
		       "progress (--max-connections-per-client)", cs->per_client);
	else
		gb_log("closed an idle connection to make room for a new one (%s)",
		       mine + 1 > cs->per_client ? "--max-connections-per-client"
						 : "near --max-connections");
}

static void gb_http_notify(void *cls, struct MHD_Connection *c, void **socket_context,
			   enum MHD_ConnectionNotificationCode toe)
{
	gb_server *srv = cls;
	struct gb_conns *cs = srv->conns;
	gb_conn *k = *socket_context;

	if (toe == MHD_CONNECTION_NOTIFY_STARTED) {
		const union MHD_ConnectionInfo *i =
			MHD_get_connection_info(c, MHD_CONNECTION_INFO_CONNECTION_FD);

		k = calloc(1, sizeof *k);
		*socket_context = k;
		if (k == NULL)
			return;     /* untracked: only the idle timeout applies */
		const union MHD_ConnectionInfo *a =
			MHD_get_connection_info(c, MHD_CONNECTION_INFO_CLIENT_ADDRESS);

		k->fd = i != NULL ? i->connect_fd : -1;
		k->t0 = gb_mono();
		if (a != NULL && a->client_addr != NULL)
			memcpy(&k->addr, a->client_addr,
			       a->client_addr->sa_family == AF_INET6 ? sizeof(struct sockaddr_in6)
								      : sizeof(struct sockaddr_in));
		pthread_mutex_lock(&cs->mu);
		k->next = cs->head.next;
		k->prev = &cs->head;
		cs->head.next->prev = k;
		cs->head.next = k;
		gb_conns_room(cs, k);
		pthread_mutex_unlock(&cs->mu);
	} else if (toe == MHD_CONNECTION_NOTIFY_CLOSED && k != NULL) {
		pthread_mutex_lock(&cs->mu);
		k->prev->next = k->next;
		k->next->prev = k->prev;
		pthread_mutex_unlock(&cs->mu);
		free(k);
		*socket_context = NULL;
	}
}

/*
 * Once every 250 ms: a connection whose request has been arriving for longer than the
 * deadline (head and body; an idle keep-alive connection counts from its last response)
 * has its socket shut down, so MHD closes it on its next poll. The socket is shut while
 * the connection is still listed, and MHD unlists it (NOTIFY_CLOSED, under the same
 * mutex) before it closes the descriptor, so the descriptor is never a reused one.
 */
static void *gb_conns_watch(void *arg)
{
	struct gb_conns *cs = arg;
	struct timespec ts;

	pthread_mutex_lock(&cs->mu);
	while (!cs->stop) {
		double now = gb_mono();
		gb_conn *k;

		for (k = cs->head.next; k != &cs->head; k = k->next)
			if (!k->busy && !k->closed && k->fd >= 0 && now - k->t0 > cs->deadline) {
				shutdown(k->fd, SHUT_RDWR);
				k->closed = 1;
				gb_log("closed a connection whose request took more than %g s to "
				       "arrive (--request-deadline)", cs->deadline);
			}
		clock_gettime(CLOCK_REALTIME, &ts);
		ts.tv_nsec += 250000000L;
		if (ts.tv_nsec >= 1000000000L) {
			ts.tv_sec++;
			ts.tv_nsec -= 1000000000L;
		}
		pthread_cond_timedwait(&cs->cv, &cs->mu, &ts);
	}
	pthread_mutex_unlock(&cs->mu);
	return NULL;
}

static int gb_conns_start(gb_server *srv)
{
	struct gb_conns *cs = calloc(1, sizeof *cs);

	if (cs == NULL)
		return -1;
	pthread_mutex_init(&cs->mu, NULL);
	pthread_cond_init(&cs->cv, NULL);
	cs->head.next = cs->head.prev = &cs->head;
	cs->deadline = (double)srv->cfg->request_deadline;
	cs->per_client = srv->cfg->max_per_client;
	cs->high = srv->cfg->max_connections - srv->cfg->max_connections / 8;
	if (pthread_create(&cs->thread, NULL, gb_conns_watch, cs) != 0) {
		pthread_cond_destroy(&cs->cv);
		pthread_mutex_destroy(&cs->mu);
		free(cs);
		return -1;
	}
	srv->conns = cs;
	return 0;
}

/* Stop the watchdog (the list itself goes when the daemon has closed every connection). */
static void gb_conns_stop_watch(gb_server *srv)
{
	struct gb_conns *cs = srv->conns;

	if (cs == NULL || cs->stop)
		return;
	pthread_mutex_lock(&cs->mu);
	cs->stop = 1;
	pthread_cond_signal(&cs->cv);
	pthread_mutex_unlock(&cs->mu);
	pthread_join(cs->thread, NULL);
}

static void gb_conns_free(gb_server *srv)
{
	struct gb_conns *cs = srv->conns;

	if (cs == NULL)
		return;
	gb_conns_stop_watch(srv);
	pthread_cond_destroy(&cs->cv);
	pthread_mutex_destroy(&cs->mu);
	free(cs);
	srv->conns = NULL;
}

/* --- the request target and the headers ------------------------------------------- */

static int gb_hexval(char ch)
{
	if (ch >= '0' && ch <= '9')
		return ch - '0';
	if (ch >= 'a' && ch <= 'f')
		return ch - 'a' + 10;
	if (ch >= 'A' && ch <= 'F')
		return ch - 'A' + 10;
	return -1;
}

/*
 * Why the raw request target does not decode cleanly, or NULL: a control byte, a '%' not
 * followed by two hex digits, an encoded NUL, or bytes (escaped or not) that are not UTF-8
 * (overlong forms and surrogates included). The path and the query alike: MHD decodes
 * both, and a decoded NUL would cut the string the routes see.
 */
static const char *gb_uri_problem(const char *u)
{
	unsigned need = 0, cp = 0, len = 0;
	const char *p;

	for (p = u; *p != '\0'; p++) {
		unsigned b = (unsigned char)*p;

		if (b < 0x20 || b == 0x7f)
			return "a control character in the request target";
		if (b == '%') {
			int hi = gb_hexval(p[1]), lo = hi < 0 ? -1 : gb_hexval(p[2]);

			if (hi < 0 || lo < 0)
				return "a '%' not followed by two hex digits";
			b = (unsigned)(hi * 16 + lo);
			p += 2;
			if (b == 0)
				return "an encoded NUL (%00)";
		}
		if (need == 0) {
			if (b < 0x80)
				continue;
			if (b >= 0xc2 && b <= 0xdf) {
				need = 1, cp = b & 0x1f;
			} else if (b >= 0xe0 && b <= 0xef) {
				need = 2, cp = b & 0x0f;
			} else if (b >= 0xf0 && b <= 0xf4) {
				need = 3, cp = b & 0x07;
			} else {
				return "bytes that are not UTF-8";
			}
			len = need + 1;
		} else {
			if ((b & 0xc0) != 0x80)
				return "bytes that are not UTF-8";
			cp = (cp << 6) | (b & 0x3f);
			if (--need == 0 &&
			    ((len == 3 && (cp < 0x800 || (cp >= 0xd800 && cp <= 0xdfff))) ||
			     (len == 4 && (cp < 0x10000 || cp > 0x10ffff))))
				return "bytes that are not UTF-8 (an overlong form or a surrogate)";
		}
	}
	return need == 0 ? NULL : "bytes that are not UTF-8 (a truncated sequence)";
}

/* The request being handled on MHD's thread (for the status and job of its log line). */
static _Thread_local gb_req *gb_http_current;

void gb_http_note_job(const char *id)
{
	if (gb_http_current != NULL && id != NULL)
		snprintf(gb_http_current->job, sizeof gb_http_current->job, "%.64s", id);
}

/* A request id: 16 hex digits, a per-process random half and a counter (MHD's thread
 * only). */
static void gb_http_new_rid(char out[17])
{
	static unsigned long long salt, next;

	if (salt == 0) {
		struct timespec ts;

		clock_gettime(CLOCK_REALTIME, &ts);
		salt = ((unsigned long long)ts.tv_nsec ^ ((unsigned long long)getpid() << 20) ^
			(unsigned long long)ts.tv_sec) & 0xffffffffull;
		salt |= 1;
	}
	static const char hex[] = "0123456789abcdef";
	unsigned long long v = salt << 32 | (++next & 0xffffffffull);
	int i;

	for (i = 15; i >= 0; i--, v >>= 4)
		out[i] = hex[v & 15];
	out[16] = '\0';
}

/* The URI log callback: the request state, made with the raw target in hand. */
static void *gb_http_uri(void *cls, const char *uri, struct MHD_Connection *c)
{
	gb_server *srv = cls;
	gb_req *req = calloc(1, sizeof *req);

	(void)c;
	if (req == NULL)
		return NULL;
	gb_buf_init(&req->body, srv->cfg->max_body);
	req->bad_uri = gb_uri_problem(uri);
	gb_http_new_rid(req->rid);
	snprintf(req->path, sizeof req->path, "%s", uri ? uri : "");
	req->t0 = gb_clock_s();
	return req;
}

typedef struct gb_hdr_scan {
	int host, clen, te;          /* how many Host, Content-Length, Transfer-Encoding */
	const char *clen_first;      /* the first Content-Length's value */
	int clen_differ;             /* two Content-Lengths with different values */
} gb_hdr_scan;

static enum MHD_Result gb_hdr_count(void *cls, enum MHD_ValueKind kind, const char *key,
				    const char *value)
{
	gb_hdr_scan *h = cls;

	(void)kind;
	if (strcasecmp(key, MHD_HTTP_HEADER_HOST) == 0) {
		h->host++;
	} else if (strcasecmp(key, MHD_HTTP_HEADER_CONTENT_LENGTH) == 0) {
		if (h->clen++ == 0)
			h->clen_first = value;
		else if (value == NULL || h->clen_first == NULL || strcmp(value, h->clen_first) != 0)
			h->clen_differ = 1;
	} else if (strcasecmp(key, MHD_HTTP_HEADER_TRANSFER_ENCODING) == 0) {
		h->te++;
	}
	return MHD_YES;
}

/*
 * 1 when the Host header names this server: an IP literal (which DNS cannot rebind),
 * localhost, or a name --host lists; the port, when present, is digits (not compared:
 * a proxy may forward from another port).
 */
static int gb_host_ok(gb_server *srv, const char *h)
{
	char name[256];
	const char *port;
	size_t n;
	unsigned char buf[16];

	if (h[0] == '[') {
		const char *e = strchr(h, ']');

		if (e == NULL || (size_t)(e - h - 1) >= sizeof name)
			return 0;
		n = (size_t)(e - h - 1);
		memcpy(name, h + 1, n);
		name[n] = '\0';
		port = e[1] == ':' ? e + 2 : (e[1] == '\0' ? NULL : "x");
		if (inet_pton(AF_INET6, name, buf) != 1)
			return 0;
	} else {
		const char *colon = strrchr(h, ':');

		n = colon ? (size_t)(colon - h) : strlen(h);
		if (n == 0 || n >= sizeof name)
			return 0;
		memcpy(name, h, n);
		name[n] = '\0';
		port = colon ? colon + 1 : NULL;
		if (n > 1 && name[n - 1] == '.')
			name[--n] = '\0';
		if (inet_pton(AF_INET, name, buf) != 1 && strcasecmp(name, "localhost") != 0 &&
		    !gb_list_has(srv->cfg->hosts, name, n))
			return 0;
	}
	if (port != NULL) {
		if (*port == '\0')
			return 0;
		for (; *port != '\0'; port++)
			if (*port < '0' || *port > '9')
				return 0;
	}
	return 1;
}

/* 1 when origin is the page's own: "http://" followed by the Host header. */
static int gb_same_origin(const char *origin, const char *host)
{
	return host != NULL && strncasecmp(origin, "http://", 7) == 0 &&
	       strcasecmp(origin + 7, host) == 0;
}

/*
 * The checks every request passes once its headers are in, before the body: the target
 * decodes cleanly, one Host that names this server (HTTP/1.1 must send it), at most one
 * Content-Length value and not beside Transfer-Encoding, and an Origin (sent by browsers
 * on cross-origin and on POST requests) that is this page's own or allowed. A problem is
 * queued for the first that fails, and 1 returned.
 */
static int gb_http_screen(gb_server *srv, struct MHD_Connection *c, const char *url,
			  const char *version, gb_req *req, enum MHD_Result *rc)
{
	const char *host = MHD_lookup_connection_value(c, MHD_HEADER_KIND, MHD_HTTP_HEADER_HOST);
	const char *origin = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "Origin");
	gb_hdr_scan h;

	memset(&h, 0, sizeof h);
	MHD_get_connection_values(c, MHD_HEADER_KIND, gb_hdr_count, &h);
	if (req->bad_uri != NULL) {
		*rc = gb_http_problem(srv, c, 400, "bad-request", "Bad request", NULL,
				      "the request target holds %s; percent-encode the path and "
				      "query as UTF-8", req->bad_uri);
		return 1;
	}
	if (h.host > 1 || (h.host == 0 && strcmp(version, MHD_HTTP_VERSION_1_0) != 0)) {
		if (h.host > 1)
			*rc = gb_http_problem(srv, c, 400, "bad-request", "Bad request", url,
					      "the request has %d Host headers; send one", h.host);
		else
			*rc = gb_http_problem(srv, c, 400, "bad-request", "Bad request", url,
					      "an HTTP/1.1 request needs a Host header");
		return 1;
	}
	if (h.clen_differ || (h.clen > 0 && h.te > 0)) {
		*rc = gb_http_problem(srv, c, 400, "bad-request", "Bad request", url, "%s",
				      h.clen_differ ? "the request has Content-Length headers with "
						      "different values"
						    : "the request has both Content-Length and "
						      "Transfer-Encoding");
		return 1;
	}
	if (host != NULL && !gb_host_ok(srv, host)) {
		*rc = gb_http_problem(srv, c, 421, "misdirected-request", "Misdirected request",
				      url, "the Host header '%.200s' does not name this server; "
				      "start it with --host NAME to serve that name (IP literals "
				      "and localhost are always served)", host);
		return 1;
	}
	if (origin != NULL && !gb_same_origin(origin, host) &&
	    !gb_http_origin_allowed(srv, origin)) {
		*rc = gb_http_problem(srv, c, 403, "cross-origin", "Cross-origin request refused",
				      url, "a page of '%.200s' may not use this service; start it "
				      "with --allow-origin %.200s to allow that origin", origin,
				      origin);
		return 1;
	}
	return 0;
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
	gb_http_cors(srv, c, r);
	if (gb_http_current != NULL) {
		MHD_add_response_header(r, "X-Request-Id", gb_http_current->rid);
		gb_http_current->status = status;
	}
	gb_conn_set_busy(srv, c, 1);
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

static enum MHD_Result gb_http_access_in(void *cls, struct MHD_Connection *c,
					 const char *url, const char *method,
					 const char *version, const char *data,
					 size_t *data_size, void **ctx)
{
	gb_server *srv = cls;
	gb_req *req = *ctx;
	size_t n = *data_size;
	enum MHD_Result rc;

	if (req == NULL)
		return MHD_NO;          /* the URI callback could not allocate it */
	if (!req->started) {
		req->started = 1;
		gb_conn_set_active(srv, c);
		if (gb_http_screen(srv, c, url, version, req, &rc)) {
			req->answered = 1;    /* drop whatever body follows */
			return rc;
		}
		if (gb_http_too_long(c, srv->cfg->max_body)) {
			req->too_large = 1;
			return gb_http_too_large(srv, c, url);
		}
		return MHD_YES;
	}
	if (req->answered) {
		*data_size = 0;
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

/* The access handler with the request made current (its status and job are noted). */
static enum MHD_Result gb_http_access(void *cls, struct MHD_Connection *c, const char *url,
				      const char *method, const char *version,
				      const char *data, size_t *data_size, void **ctx)
{
	gb_req *req = *ctx;
	enum MHD_Result rc;

	if (req != NULL && req->method[0] == '\0')
		snprintf(req->method, sizeof req->method, "%s", method ? method : "");
	gb_http_current = req;
	rc = gb_http_access_in(cls, c, url, method, version, data, data_size, ctx);
	gb_http_current = NULL;
	return rc;
}

/* The job id in a /v1/jobs/{id}... target, into job ("" when none). */
static void gb_http_path_job(const char *path, char job[65])
{
	size_t i;

	if (job[0] != '\0' || strncmp(path, "/v1/jobs/", 9) != 0)
		return;
	for (i = 0; i < 64; i++) {
		char ch = path[9 + i];

		if (!((ch >= '0' && ch <= '9') || (ch >= 'a' && ch <= 'f')))
			return;
	}
	if (path[9 + 64] != '\0' && path[9 + 64] != '/' && path[9 + 64] != '?')
		return;
	memcpy(job, path + 9, 64);
	job[64] = '\0';
}

static void gb_http_completed(void *cls, struct MHD_Connection *c, void **ctx,
			      enum MHD_RequestTerminationCode toe)
{
	gb_req *req = *ctx;

	(void)toe;
	gb_conn_set_busy(cls, c, 0);
	if (req == NULL)
		return;
	if (gb_log_json()) {
		gb_http_path_job(req->path, req->job);
		gb_log_request(req->rid, req->job, req->method, req->path, req->status,
			       1e3 * (gb_clock_s() - req->t0));
	}
	gb_buf_clear(&req->body);
	free(req);
	*ctx = NULL;
}

static void gb_http_log(void *cls, const char *fmt, va_list ap)
	__attribute__((format(printf, 2, 0)));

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
	if (gb_conns_start(srv) != 0) {
		snprintf(err, errsize, "cannot start the connection watchdog");
		return -1;
	}
	srv->daemon = MHD_start_daemon(
		flags, (uint16_t)srv->cfg->port, NULL, NULL, gb_http_access, srv,
		MHD_OPTION_EXTERNAL_LOGGER, gb_http_log, srv,
		MHD_OPTION_SOCK_ADDR, (const struct sockaddr *)&srv->cfg->addr,
		MHD_OPTION_CONNECTION_LIMIT, srv->cfg->max_connections,
		MHD_OPTION_CONNECTION_TIMEOUT, srv->cfg->timeout,
		/* the per-client limit is gb_conns_room's, which can make room */
		MHD_OPTION_NOTIFY_COMPLETED, gb_http_completed, srv,
		MHD_OPTION_NOTIFY_CONNECTION, gb_http_notify, srv,
		MHD_OPTION_URI_LOG_CALLBACK, gb_http_uri, srv,
		MHD_OPTION_END);
	if (srv->daemon == NULL) {
		gb_conns_free(srv);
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
	gb_conns_stop_watch(srv);
	if (srv->daemon != NULL)
		MHD_stop_daemon(srv->daemon);
	srv->daemon = NULL;
	gb_conns_free(srv);
	/* After quiesce the listening socket is ours to close, once the daemon is gone. */
	if (srv->listen_fd >= 0)
		close(srv->listen_fd);
	srv->listen_fd = -1;
}
