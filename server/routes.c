/*
 * routes.c: the handlers of API.md (see routes.h).
 *
 * Every route answers from the store and the in-memory registry; none computes. The
 * cache hit of POST /v1/jobs is one parse, one hash and one indexed read. Errors are
 * application/problem+json with type, title, status and detail; a spec error also has
 * the JSON pointer that the api layer found.
 *
 * The dashboard's files (static.h) answer GET / and GET /NAME of each embedded file.
 *
 * DELETE of a running job sets its cancel flag and answers 202 at once with the status
 * document as it stands (usually still "running"): the worker stops within a few ms,
 * and waiting for it here would stall every other connection on this thread.
 */
#include "server/routes.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include <gnutls/crypto.h>

#include "server/doc.h"
#include "server/hot.h"
#include "server/log.h"
#include "server/sse.h"
#include "server/static.h"

#define GB_LIST_DEFAULT 50
#define GB_LIST_MAX 500

/* What a path names. */
typedef enum gb_route {
	GB_R_NONE, GB_R_STATIC, GB_R_HEALTH, GB_R_METRICS, GB_R_OPENAPI,
	GB_R_JOBS, GB_R_JOB, GB_R_RESULT, GB_R_EVENTS, GB_R_PARTIAL
} gb_route;

/* The route of url, with the job id (if any) copied into id. */
static gb_route gb_route_match(const char *url, char id[GB_ID_LEN + 1], int *bad_id)
{
	const char *rest, *slash;
	size_t n;

	*bad_id = 0;
	if (strcmp(url, "/healthz") == 0)
		return GB_R_HEALTH;
	if (strcmp(url, "/metrics") == 0)
		return GB_R_METRICS;
	if (strcmp(url, "/v1/openapi.json") == 0)
		return GB_R_OPENAPI;
	if (strcmp(url, "/v1/jobs") == 0)
		return GB_R_JOBS;
	if (strncmp(url, "/v1/jobs/", 9) != 0)
		return gb_static_find(url) != NULL ? GB_R_STATIC : GB_R_NONE;
	rest = url + 9;
	slash = strchr(rest, '/');
	n = slash ? (size_t)(slash - rest) : strlen(rest);
	if (n == 0)
		return GB_R_NONE;
	if (n == GB_ID_LEN) {
		memcpy(id, rest, n);
		id[n] = '\0';
	}
	*bad_id = n != GB_ID_LEN || !gb_id_valid(id);
	if (slash == NULL)
		return GB_R_JOB;
	if (strcmp(slash, "/result") == 0)
		return GB_R_RESULT;
	if (strcmp(slash, "/events") == 0)
		return GB_R_EVENTS;
	if (strcmp(slash, "/partial") == 0)
		return GB_R_PARTIAL;
	return GB_R_NONE;
}

/* Allow header of each route. */
static const char *gb_route_allow(gb_route r)
{
	switch (r) {
	case GB_R_JOBS: return "GET, HEAD, POST, OPTIONS";
	case GB_R_JOB: return "GET, HEAD, DELETE, OPTIONS";
	default: return "GET, HEAD, OPTIONS";
	}
}

static enum MHD_Result gb_store_trouble(gb_server *srv, struct MHD_Connection *c,
					const char *url)
{
	gb_log("store: %s", gb_store_errmsg(srv->store));
	if (gb_store_full(srv->store))
		return gb_http_problem(srv, c, 507, "store-full", "No room in the store", url,
				       "the job store has no room for this job (the disk is "
				       "full, or the store reached --store-max-bytes): free "
				       "space or raise the cap, then try again");
	return gb_http_problem(srv, c, 500, "store-error", "Store error", url,
			       "the job store could not be read or written; try again");
}

static enum MHD_Result gb_unknown_job(gb_server *srv, struct MHD_Connection *c,
				      const char *url)
{
	return gb_http_problem(srv, c, 404, "not-found", "No such job", url,
			       "no job has this id");
}

/* Queue the status document of row with status code (and Location when asked). */
static enum MHD_Result gb_send_status(gb_server *srv, struct MHD_Connection *c,
				      unsigned status, const gb_row *row, int cached,
				      int location)
{
	struct MHD_Response *r;
	char loc[16 + GB_ID_LEN];
	gb_buf b;

	gb_buf_init(&b, 0);
	gb_doc_status(&b, row, gb_server_progress(srv, row), cached, 1);
	r = gb_http_response_buf("application/json", &b);
	if (r != NULL && location) {
		snprintf(loc, sizeof loc, "/v1/jobs/%s", row->id);
		MHD_add_response_header(r, MHD_HTTP_HEADER_LOCATION, loc);
	}
	return gb_http_queue(srv, c, status, r);
}

/* Read the row of id and answer with it; 500 if it cannot be read. */
static enum MHD_Result gb_send_row(gb_server *srv, struct MHD_Connection *c, const char *url,
				   const char *id, unsigned status, int cached, int location)
{
	enum MHD_Result rc;
	gb_row row;
	int got = gb_store_get(srv->store, id, 1, &row);

	if (got != GB_STORE_OK)
		return gb_store_trouble(srv, c, url);
	if (row.state == GB_STATE_DONE && status == MHD_HTTP_ACCEPTED)
		status = MHD_HTTP_OK, cached = 1;
	rc = gb_send_status(srv, c, status, &row, cached, location);
	gb_row_clear(&row);
	return rc;
}

static enum MHD_Result gb_queue_full_problem(gb_server *srv, struct MHD_Connection *c,
					     const char *url)
{
	gb_problem p;
	struct MHD_Response *r;

	gb_problem_set(&p, 503, "queue-full", "Queue full", NULL,
		       "%zu jobs are waiting already; retry later", gb_queue_depth(srv->queue));
	r = gb_http_response_problem(&p, url, NULL, NULL);
	if (r != NULL)
		MHD_add_response_header(r, MHD_HTTP_HEADER_RETRY_AFTER, "5");
	return gb_http_queue(srv, c, 503, r);
}

/* The result text of a finished job, for a spec's from_job (api.h). */
static char *gb_jobs_lookup(const char *id, size_t *len, void *ctx)
{
	gb_state st;
	char *blob = NULL;

	if (gb_store_result(ctx, id, &st, &blob, len) != GB_STORE_OK || st != GB_STATE_DONE) {
		free(blob);
		return NULL;
	}
	return blob;
}

/* POST /v1/jobs */
/*
 * 1 for application/json or application/<x>+json, with parameters or not. Anything else
 * (text/plain, a form) is what a page of another site can send without a preflight.
 */
static int gb_json_media_type(const char *v)
{
	size_t n;

	if (v == NULL)
		return 0;
	while (*v == ' ' || *v == '\t')
		v++;
	n = strcspn(v, "; \t");
	if (n == 16 && strncasecmp(v, "application/json", 16) == 0)
		return 1;
	return n > 17 && strncasecmp(v, "application/", 12) == 0 &&
	       strncasecmp(v + n - 5, "+json", 5) == 0;
}

static enum MHD_Result gb_jobs_post(gb_server *srv, struct MHD_Connection *c, const char *url,
				    gb_req *req)
{
	char id[GB_ID_LEN + 1];
	enum MHD_Result rc;
	gb_submit what;
	gb_problem p;
	gb_job *job;
	gb_row row;
	int got;

	memset(&p, 0, sizeof p);
	if (!gb_json_media_type(MHD_lookup_connection_value(c, MHD_HEADER_KIND,
							    MHD_HTTP_HEADER_CONTENT_TYPE)))
		return gb_http_problem(srv, c, 415, "unsupported-media-type",
				       "Unsupported media type", url, "a job spec is JSON: send it "
				       "with the header 'Content-Type: application/json'");
	{
		/* the same bytes as a recent cache hit: its answer (hot.h) */
		char *doc;
		size_t doc_len;

		if (gb_hot_get(srv->hot, req->body.data ? req->body.data : "", req->body.len, id,
			       &doc, &doc_len)) {
			gb_http_note_job(id);
			atomic_fetch_add(&srv->metrics->cache_hits, 1);
			return gb_http_queue(srv, c, 200,
					     gb_http_response("application/json", doc, doc_len));
		}
	}
	job = gb_job_parse_ex(req->body.data ? req->body.data : "", req->body.len,
			      gb_jobs_lookup, srv->store, &p);
	if (job == NULL)
		return gb_http_queue(srv, c, (unsigned)p.status,
				     gb_http_response_problem(&p, url, NULL, NULL));
	if (gb_job_id_get(job, id) != 0) {
		rc = gb_http_problem(srv, c, 500, "internal", "Internal error", url,
				     "the job id could not be computed");
		goto done;
	}
	gb_http_note_job(id);
	got = gb_store_get(srv->store, id, 1, &row);
	if (got == GB_STORE_OK && row.state != GB_STATE_FAILED &&
	    row.state != GB_STATE_CANCELLED) {
		if (row.state == GB_STATE_DONE) {
			gb_buf b;

			atomic_fetch_add(&srv->metrics->cache_hits, 1);
			gb_buf_init(&b, 0);
			gb_doc_status(&b, &row, 1, 1, 1);
			if (!b.failed)
				gb_hot_put(srv->hot, req->body.data ? req->body.data : "",
					   req->body.len, id, b.data, b.len);
			rc = gb_http_queue(srv, c, 200, gb_http_response_buf("application/json",
									     &b));
		} else {
			rc = gb_send_status(srv, c, 202, &row, 0, 1);
		}
		gb_row_clear(&row);
		goto done;
	}
	if (got == GB_STORE_OK)
		gb_row_clear(&row);
	else if (got == GB_STORE_ERROR) {
		rc = gb_store_trouble(srv, c, url);
		goto done;
	}
	if (gb_queue_full(srv->queue)) {
		rc = gb_queue_full_problem(srv, c, url);
		goto done;
	}
	if (gb_store_submit(srv->store, id, gb_job_kind(job), gb_job_canonical(job),
			    gb_job_canonical_len(job), &what) != GB_STORE_OK) {
		rc = gb_store_trouble(srv, c, url);
		goto done;
	}
	if (what != GB_SUBMIT_EXISTING) {
		/* Forced: the room was checked above and only this thread pushes. */
		if (gb_queue_push(srv->queue, id, 1) != 0)
			gb_log_job(id, "stored but not queued (out of memory or shutting "
			       "down); it runs after the next start");
		atomic_fetch_add(&srv->metrics->submitted, 1);
		gb_pool_touch(srv->pool);
	}
	rc = gb_send_row(srv, c, url, id, 202, 0, 1);
done:
	gb_job_free(job);
	return rc;
}

/* A bad query parameter: 400 naming it. */
static enum MHD_Result gb_bad_param(gb_server *srv, struct MHD_Connection *c, const char *url,
				    const char *name, const char *why)
{
	gb_problem p;

	gb_problem_set(&p, 400, "invalid-parameter", "Invalid query parameter", NULL,
		       "query parameter '%s' %s", name, why);
	return gb_http_queue(srv, c, 400, gb_http_response_problem(&p, url, "parameter", name));
}

/* Cursor text of seq: "c" + hex. Opaque to clients; "c" is the format's version. */
static int gb_cursor_parse(const char *s, long long *seq)
{
	unsigned long long v = 0;
	const char *p;

	if (s[0] != 'c' || s[1] == '\0' || strlen(s) > 16)
		return -1;
	for (p = s + 1; *p != '\0'; p++) {
		int d = (*p >= '0' && *p <= '9') ? *p - '0' : (*p >= 'a' && *p <= 'f') ? *p - 'a' + 10 : -1;
		if (d < 0)
			return -1;
		v = v * 16 + (unsigned)d;
	}
	if (v == 0 || v > (unsigned long long)1 << 62)
		return -1;
	*seq = (long long)v;
	return 0;
}

/* 1 when kind is one this build runs or one the contract (API.md) names: a filter on a
 * kind this build does not run (yet) gives an empty page, not an error. */
static int gb_kind_known(const char *kind)
{
	static const char *const contract[] = {
		"simulate", "bifurcation", "lyapunov", "ihb", "basin", "control", "stability", NULL
	};
	size_t i;

	for (i = 0; gb_job_kinds[i] != NULL; i++)
		if (strcmp(kind, gb_job_kinds[i]) == 0)
			return 1;
	for (i = 0; contract[i] != NULL; i++)
		if (strcmp(kind, contract[i]) == 0)
			return 1;
	return 0;
}

/* GET /v1/jobs */
static enum MHD_Result gb_jobs_list(gb_server *srv, struct MHD_Connection *c, const char *url)
{
	const char *st = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "status");
	const char *kind = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "kind");
	const char *lim = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "limit");
	const char *cur = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "cursor");
	int state = -1, limit = GB_LIST_DEFAULT, n = 0, i;
	long long before = 0;
	gb_row *rows = NULL;
	enum MHD_Result rc;
	char *end;
	gb_buf b;

	gb_buf_init(&b, 0);
	if (st != NULL && (state = gb_state_parse(st)) < 0)
		return gb_bad_param(srv, c, url, "status", "must be one of queued, running, "
				    "done, failed, cancelled");
	if (kind != NULL && !gb_kind_known(kind))
		return gb_bad_param(srv, c, url, "kind", "is not a job kind of this server");
	if (lim != NULL) {
		long v = (lim[0] >= '0' && lim[0] <= '9') ? strtol(lim, &end, 10) : 0;
		if (lim[0] < '0' || lim[0] > '9' || *end != '\0' || v < 1 || v > GB_LIST_MAX)
			return gb_bad_param(srv, c, url, "limit", "must be an integer in [1, 500]");
		limit = (int)v;
	}
	if (cur != NULL && gb_cursor_parse(cur, &before) != 0)
		return gb_bad_param(srv, c, url, "cursor", "is not a cursor this server gave");
	rows = calloc((size_t)limit + 1, sizeof *rows);
	if (rows == NULL)
		return gb_http_queue(srv, c, 500, NULL);
	if (gb_store_list(srv->store, state, kind, before, limit + 1, rows, &n) != GB_STORE_OK) {
		rc = gb_store_trouble(srv, c, url);
		goto done;
	}
	gb_buf_puts(&b, "{\"jobs\":[");
	for (i = 0; i < n && i < limit; i++) {
		if (i > 0)
			gb_buf_puts(&b, ",");
		gb_doc_status(&b, &rows[i], gb_server_progress(srv, &rows[i]), 0, 0);
	}
	if (n > limit)
		gb_buf_printf(&b, "],\"next_cursor\":\"c%llx\"}", (unsigned long long)rows[limit - 1].seq);
	else
		gb_buf_puts(&b, "],\"next_cursor\":null}");
	rc = gb_http_queue(srv, c, 200, gb_http_response_buf("application/json", &b));
done:
	for (i = 0; i < n; i++)
		gb_row_clear(&rows[i]);
	free(rows);
	gb_buf_clear(&b);
	return rc;
}

/* GET /v1/jobs/{id} */
static enum MHD_Result gb_job_get(gb_server *srv, struct MHD_Connection *c, const char *url,
				  const char *id)
{
	enum MHD_Result rc;
	gb_row row;
	int got = gb_store_get(srv->store, id, 1, &row);

	if (got == GB_STORE_NONE)
		return gb_unknown_job(srv, c, url);
	if (got != GB_STORE_OK)
		return gb_store_trouble(srv, c, url);
	rc = gb_send_status(srv, c, 200, &row, 0, 0);
	gb_row_clear(&row);
	return rc;
}

/* 409 for a job in the wrong state, with "job_status". */
static enum MHD_Result gb_wrong_state(gb_server *srv, struct MHD_Connection *c,
				      const char *url, gb_state st, const char *what)
{
	gb_problem p;

	gb_problem_set(&p, 409, "wrong-state", "Job in the wrong state", NULL,
		       "the job is %s: %s", gb_state_str(st), what);
	return gb_http_queue(srv, c, 409,
			     gb_http_response_problem(&p, url, "job_status", gb_state_str(st)));
}

/* GET /v1/jobs/{id}/result */
static enum MHD_Result gb_job_result(gb_server *srv, struct MHD_Connection *c,
				     const char *url, const char *id)
{
	char etag[GB_ID_LEN + 3], *blob = NULL;
	struct MHD_Response *r;
	unsigned status = 200;
	gb_state st;
	size_t len;
	int got = gb_store_result(srv->store, id, &st, &blob, &len);

	if (got == GB_STORE_NONE)
		return gb_unknown_job(srv, c, url);
	if (got != GB_STORE_OK)
		return gb_store_trouble(srv, c, url);
	if (st != GB_STATE_DONE)
		return gb_wrong_state(srv, c, url, st, "its result exists only once it is done");
	snprintf(etag, sizeof etag, "\"%s\"", id);
	if (gb_http_etag_matches(c, etag)) {
		free(blob);
		status = 304;
		r = gb_http_response(NULL, NULL, 0);
	} else {
		r = gb_http_response("application/json", blob, len);
	}
	if (r != NULL)
		MHD_add_response_header(r, MHD_HTTP_HEADER_ETAG, etag);
	return gb_http_queue(srv, c, status, r);
}

/*
 * GET /v1/jobs/{id}/partial?from=k: the finished values of a running sweep, items k on,
 * in the order they finished (each names its index in the spec's values), with the
 * job's stage; next is the from of the following call. A queued or ended job has none
 * (an ended one's values are in its result); nor has a kind without partial values.
 */
static enum MHD_Result gb_job_partial(gb_server *srv, struct MHD_Connection *c,
				      const char *url, const char *id)
{
	const char *fs = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "from");
	gb_tasks_note note = { "", "", 0, -1 };
	size_t from = 0, len = 0, count = 0;
	char *items = NULL, *end;
	int truncated = 0, got;
	double progress;
	gb_row row;
	gb_buf b;

	if (fs != NULL) {
		unsigned long long v = strtoull(fs, &end, 10);

		if (fs[0] < '0' || fs[0] > '9' || *end != '\0' || v > (1ull << 40))
			return gb_bad_param(srv, c, url, "from", "must be a whole number >= 0 "
					    "(the next of the previous answer)");
		from = (size_t)v;
	}
	got = gb_store_get(srv->store, id, 0, &row);
	if (got == GB_STORE_NONE)
		return gb_unknown_job(srv, c, url);
	if (got != GB_STORE_OK)
		return gb_store_trouble(srv, c, url);
	progress = gb_server_progress(srv, &row);
	if (row.state == GB_STATE_RUNNING &&
	    gb_pool_partial(srv->pool, id, from, &items, &len, &count, &truncated,
			    &note) < 0) {
		gb_row_clear(&row);
		return gb_http_problem(srv, c, 500, "out-of-memory", "Out of memory", url,
				       "the partial results could not be copied; try again");
	}
	if (items == NULL)
		count = from;
	gb_buf_init(&b, 0);
	gb_buf_puts(&b, "{\"id\":");
	gb_buf_json_str(&b, row.id);
	gb_buf_puts(&b, ",\"kind\":");
	gb_buf_json_str(&b, row.kind);
	gb_buf_puts(&b, ",\"status\":");
	gb_buf_json_str(&b, gb_state_str(row.state));
	gb_buf_puts(&b, ",\"progress\":");
	gb_buf_double(&b, progress);
	gb_doc_note(&b, &note);
	gb_buf_printf(&b, ",\"from\":%zu,\"next\":%zu,\"truncated\":%s,\"items\":[",
		      from, count > from ? count : from, truncated ? "true" : "false");
	if (items != NULL)
		gb_buf_add(&b, items, len);
	gb_buf_puts(&b, "]}");
	free(items);
	gb_row_clear(&row);
	return gb_http_queue(srv, c, 200, gb_http_response_buf("application/json", &b));
}

/* 409 for a job run outside the daemon (an owned row, store.h): not the daemon's to end;
 * the problem names the owner and how to stop it. */
static enum MHD_Result gb_owned_conflict(gb_server *srv, struct MHD_Connection *c,
					 const char *url, const gb_row *row)
{
	gb_problem p;

	gb_problem_set(&p, 409, "wrong-state", "Job in the wrong state", NULL,
		       "the job is running outside this daemon (%s, heartbeat %s), which "
		       "cannot cancel it: stop that run where it was started (Ctrl-C or kill "
		       "of its mpirun, scancel of its batch job); its row then reads failed, "
		       "and the same command or a POST goes on from what it recorded",
		       row->owner, row->heartbeat_at);
	return gb_http_queue(srv, c, 409,
			     gb_http_response_problem(&p, url, "job_status", "running"));
}

/* DELETE /v1/jobs/{id} */
static enum MHD_Result gb_job_delete(gb_server *srv, struct MHD_Connection *c,
				     const char *url, const char *id)
{
	char *error = NULL;
	enum MHD_Result rc;
	gb_problem p;
	gb_row row;
	int got, tries;

	gb_problem_set(&p, 409, "cancelled", NULL, NULL, "the job was cancelled by DELETE %s",
		       url);
	error = gb_problem_json(&p, url);
	for (tries = 0; tries < 5; tries++) {
		got = gb_store_get(srv->store, id, 0, &row);
		if (got == GB_STORE_NONE) {
			rc = gb_unknown_job(srv, c, url);
			goto done;
		}
		if (got != GB_STORE_OK)
			break;
		gb_row_clear(&row);
		if (row.state == GB_STATE_RUNNING && row.owner[0] != '\0') {
			rc = gb_owned_conflict(srv, c, url, &row);
			goto done;
		}
		if (gb_state_final(row.state)) {
			rc = gb_wrong_state(srv, c, url, row.state, "only a queued or running "
					    "job can be cancelled");
			goto done;
		}
		if (row.state == GB_STATE_RUNNING && gb_pool_cancel(srv->pool, id)) {
			rc = gb_send_row(srv, c, url, id, 202, 0, 0);
			goto done;
		}
		/* Queued, or running but not here (a row some other process left running). */
		if (row.state == GB_STATE_QUEUED)
			gb_queue_remove(srv->queue, id);
		got = gb_store_cancel(srv->store, id, row.state, error);
		if (got == GB_STORE_OK) {
			gb_pool_touch(srv->pool);
			gb_metrics_completed(srv->metrics, GB_STATE_CANCELLED, -1);
			rc = gb_send_row(srv, c, url, id, 200, 0, 0);
			goto done;
		}
		if (got != GB_STORE_NONE)
			break;
		/* The row moved on meanwhile (a worker claimed it): look again. */
	}
	rc = gb_store_trouble(srv, c, url);
done:
	free(error);
	return rc;
}

/* GET /metrics */
static enum MHD_Result gb_metrics_get(gb_server *srv, struct MHD_Connection *c,
				      const char *url)
{
	gb_metrics_now now;
	gb_buf b;

	if (gb_store_count(srv->store, now.jobs) != GB_STORE_OK)
		return gb_store_trouble(srv, c, url);
	now.queue_depth = gb_queue_depth(srv->queue);
	now.workers = gb_pool_size(srv->pool);
	gb_pool_tasks(srv->pool, &now.tasks_running, &now.tasks_completed);
	gb_buf_init(&b, 0);
	gb_metrics_render(srv->metrics, &b, &now);
	return gb_http_queue(srv, c, 200,
			     gb_http_response_buf("text/plain; version=0.0.4; charset=utf-8", &b));
}

/* A static text (copied, so MHD may free its copy). */
static enum MHD_Result gb_send_text(gb_server *srv, struct MHD_Connection *c,
				    const char *ctype, const char *text, size_t len)
{
	char *copy = malloc(len + 1);

	if (copy != NULL)
		memcpy(copy, text, len);
	return gb_http_queue(srv, c, 200, copy ? gb_http_response(ctype, copy, len) : NULL);
}

/* OPTIONS on any path: the CORS preflight. */
static enum MHD_Result gb_preflight(gb_server *srv, struct MHD_Connection *c)
{
	struct MHD_Response *r = gb_http_response(NULL, NULL, 0);

	if (r != NULL) {
		MHD_add_response_header(r, "Access-Control-Allow-Methods",
					"GET, POST, DELETE, OPTIONS");
		MHD_add_response_header(r, "Access-Control-Allow-Headers",
					"Content-Type, Authorization, If-None-Match, Last-Event-ID");
		MHD_add_response_header(r, "Access-Control-Max-Age", "86400");
	}
	return gb_http_queue(srv, c, 204, r);
}

/*
 * 1 when the request carries the configured bearer token. The SHA-256 digests of the two
 * are compared, every byte, so the time taken tells nothing of the token (its length
 * included).
 */
static int gb_authorized(gb_server *srv, struct MHD_Connection *c)
{
	const char *v = MHD_lookup_connection_value(c, MHD_HEADER_KIND,
						    MHD_HTTP_HEADER_AUTHORIZATION);
	const char *tok = srv->cfg->token;
	unsigned char a[32], b[32], diff = 0;
	size_t i;

	if (v == NULL || strncasecmp(v, "Bearer ", 7) != 0)
		return 0;
	v += 7;
	while (*v == ' ')
		v++;
	if (gnutls_hash_fast(GNUTLS_DIG_SHA256, v, strlen(v), a) != 0 ||
	    gnutls_hash_fast(GNUTLS_DIG_SHA256, tok, strlen(tok), b) != 0)
		return 0;
	for (i = 0; i < sizeof a; i++)
		diff |= (unsigned char)(a[i] ^ b[i]);
	return diff == 0;
}

static enum MHD_Result gb_unauthorized(gb_server *srv, struct MHD_Connection *c,
				       const char *url)
{
	gb_problem p;
	struct MHD_Response *r;

	gb_problem_set(&p, 401, "unauthorized", "Unauthorized", NULL,
		       "this server needs the header 'Authorization: Bearer <token>'");
	r = gb_http_response_problem(&p, url, NULL, NULL);
	if (r != NULL)
		MHD_add_response_header(r, MHD_HTTP_HEADER_WWW_AUTHENTICATE,
					"Bearer realm=\"gimbal\"");
	return gb_http_queue(srv, c, 401, r);
}

static enum MHD_Result gb_not_allowed(gb_server *srv, struct MHD_Connection *c,
				      const char *url, const char *method, gb_route route)
{
	gb_problem p;
	struct MHD_Response *r;

	gb_problem_set(&p, 405, "method-not-allowed", "Method not allowed", NULL,
		       "%.32s is not allowed on %.200s; allowed: %s", method, url,
		       gb_route_allow(route));
	r = gb_http_response_problem(&p, url, NULL, NULL);
	if (r != NULL)
		MHD_add_response_header(r, MHD_HTTP_HEADER_ALLOW, gb_route_allow(route));
	return gb_http_queue(srv, c, 405, r);
}

enum MHD_Result gb_routes_dispatch(gb_server *srv, struct MHD_Connection *c, const char *url,
				   const char *method, gb_req *req)
{
	char id[GB_ID_LEN + 1] = "";
	int bad_id, get, del, post;
	gb_route route;

	if (strcmp(method, MHD_HTTP_METHOD_OPTIONS) == 0)
		return gb_preflight(srv, c);
	if (srv->cfg->token[0] != '\0' && strncmp(url, "/v1", 3) == 0 &&
	    (url[3] == '\0' || url[3] == '/') && !gb_authorized(srv, c))
		return gb_unauthorized(srv, c, url);
	route = gb_route_match(url, id, &bad_id);
	if (route == GB_R_NONE)
		return gb_http_problem(srv, c, 404, "not-found", "Not found", url,
				       "there is nothing at this path; see /v1/openapi.json");
	get = strcmp(method, MHD_HTTP_METHOD_GET) == 0 || strcmp(method, MHD_HTTP_METHOD_HEAD) == 0;
	post = strcmp(method, MHD_HTTP_METHOD_POST) == 0;
	del = strcmp(method, MHD_HTTP_METHOD_DELETE) == 0;
	if (!(get || (post && route == GB_R_JOBS) || (del && route == GB_R_JOB)))
		return gb_not_allowed(srv, c, url, method, route);
	if (bad_id)
		return gb_unknown_job(srv, c, url);
	switch (route) {
	case GB_R_STATIC:
		return gb_static_send(srv, c, gb_static_find(url));
	case GB_R_HEALTH:
		return gb_send_text(srv, c, "application/json", "{\"status\":\"ok\"}", 15);
	case GB_R_METRICS:
		return gb_metrics_get(srv, c, url);
	case GB_R_OPENAPI:
		return gb_send_text(srv, c, "application/json", gb_openapi_json,
				    gb_openapi_json_len);
	case GB_R_JOBS:
		return post ? gb_jobs_post(srv, c, url, req) : gb_jobs_list(srv, c, url);
	case GB_R_JOB:
		return del ? gb_job_delete(srv, c, url, id) : gb_job_get(srv, c, url, id);
	case GB_R_RESULT:
		return gb_job_result(srv, c, url, id);
	case GB_R_EVENTS:
		return gb_sse_open(srv, c, id, url);
	case GB_R_PARTIAL:
		return gb_job_partial(srv, c, url, id);
	case GB_R_NONE:
		break;
	}
	return gb_http_problem(srv, c, 404, "not-found", "Not found", url, "no such route");
}
