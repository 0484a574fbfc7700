/*
 * job.c: the public face of the api layer (api.h). A job is parsed once from JSON text:
 * its kind is checked, the kind's spec validated with defaults filled, and the canonical
 * text written. After gb_job_parse returns, nothing in a gb_job changes, so threads may
 * share one (the server's HTTP thread parses, a worker runs).
 */
#include "api/desc.h"

#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/version.h"


/* Kinds of the HTTP contract (API.md) that this build does not run yet. */
static const char *const gb_job_kinds_future[] = {
	NULL
};

struct gb_job {
	const gb_kind *kind;     /* an entry of gb_kind_table (static storage) */
	void *spec;              /* the validated spec, kind->spec_size bytes, malloc'd */
	char *canonical;         /* canonical text, NUL-terminated, malloc'd */
	size_t canonical_len;    /* its length in bytes */
};

struct gb_task_result {
	const gb_kind *kind;     /* who frees data */
	void *data;              /* the kind's partial result */
};

/* "a, b, c" of the kinds this build runs, for messages. */
static void gb_job_kind_list(char *buf, size_t size)
{
	size_t i, n = 0;

	buf[0] = '\0';
	for (i = 0; gb_job_kinds[i] != NULL && n < size; i++)
		n += (size_t)snprintf(buf + n, size - n, "%s%s", i ? ", " : "", gb_job_kinds[i]);
}

/* The kind of root, from gb_kind_table; NULL with p filled when missing or unknown. */
static const gb_kind *gb_job_parse_kind(const json_t *root, gb_problem *p)
{
	const json_t *v = json_object_get(root, "kind");
	char avail[128];
	const char *s;
	size_t i;

	gb_job_kind_list(avail, sizeof avail);
	if (v == NULL) {
		gb_problem_set(p, 422, "missing-field", NULL, "/kind",
			       "the job spec needs a \"kind\" (available: %s)", avail);
		return NULL;
	}
	if (!json_is_string(v)) {
		gb_problem_set(p, 422, "invalid-type", NULL, "/kind",
			       "/kind must be a string, not %s", gb_json_type_name(v));
		return NULL;
	}
	s = json_string_value(v);
	for (i = 0; gb_kind_table[i] != NULL; i++)
		if (strcmp(s, gb_kind_table[i]->name) == 0)
			return gb_kind_table[i];
	for (i = 0; gb_job_kinds_future[i] != NULL; i++)
		if (strcmp(s, gb_job_kinds_future[i]) == 0)
			break;
	if (gb_job_kinds_future[i] != NULL)
		gb_problem_set(p, 422, "unknown-kind", NULL, "/kind",
			       "kind \"%s\" is not available in this version (available: %s)",
			       s, avail);
	else
		gb_problem_set(p, 422, "unknown-kind", NULL, "/kind",
			       "unknown kind \"%.100s\" (available: %s)", s, avail);
	return NULL;
}

/*
 * Jansson's allocations go through gb_json_malloc, which notes a failure in a per-thread
 * flag: Jansson's own error code says out of memory for some failed allocations only (a
 * failure in its lexer's buffer comes back as a syntax error, "invalid token"), and a
 * client must never be told its spec is malformed because the server ran out of memory.
 * The hooks are installed once, before the first parse (free is the C library's either
 * way, so what Jansson allocated before is freed alike).
 */
static _Thread_local int gb_json_oom;
static pthread_once_t gb_json_once = PTHREAD_ONCE_INIT;

static void *gb_json_malloc(size_t n)
{
	void *q = malloc(n);

	if (q == NULL)
		gb_json_oom = 1;
	return q;
}

static void gb_json_free(void *q)
{
	free(q);
}

static void gb_json_hooks(void)
{
	json_set_alloc_funcs(gb_json_malloc, gb_json_free);
}

/* The text as a JSON object, or NULL with p filled (400, or 500 on allocation failure). */
static json_t *gb_job_load(const char *text, size_t len, gb_problem *p)
{
	json_error_t err;
	json_t *root;

	pthread_once(&gb_json_once, gb_json_hooks);
	gb_json_oom = 0;
	root = json_loadb(text ? text : "", text ? len : 0, JSON_REJECT_DUPLICATES |
			  JSON_DECODE_INT_AS_REAL, &err);
	if (root == NULL) {
		if (json_error_code(&err) == json_error_out_of_memory || gb_json_oom)
			gb_problem_set(p, 500, "out-of-memory", NULL, "",
				       "out of memory while reading the job spec");
		else
			gb_problem_set(p, 400, "invalid-json", NULL, "",
				       "%s (line %d, column %d)", err.text, err.line,
				       err.column);
		return NULL;
	}
	if (gb_json_oom) {
		/* the parse went on past a failed allocation (a string cut short): not the spec */
		json_decref(root);
		gb_problem_set(p, 500, "out-of-memory", NULL, "",
			       "out of memory while reading the job spec");
		return NULL;
	}
	if (!json_is_object(root)) {
		gb_problem_set(p, 400, "invalid-json", NULL, "",
			       "the job spec must be a JSON object, not %s",
			       gb_json_type_name(root));
		json_decref(root);
		return NULL;
	}
	return root;
}

/* 64 lowercase hex digits. */
static int gb_job_is_id(const char *s)
{
	size_t i;

	for (i = 0; s[i] != '\0'; i++)
		if (!((s[i] >= '0' && s[i] <= '9') || (s[i] >= 'a' && s[i] <= 'f')))
			return 0;
	return i == 64;
}

/* A from_job member v at ptr: 0 when it is a job id, else 422 invalid-type. */
static int gb_job_from_id(const json_t *v, const char *ptr, gb_problem *p)
{
	if (json_is_string(v) && gb_job_is_id(json_string_value(v)))
		return 0;
	return gb_problem_set(p, 422, "invalid-type", NULL, ptr,
			      "from_job must be a job id (64 hex digits)");
}

/* The stored result of job id v as a tree (NULL when the store has none, or it does
 * not parse); lookup is not NULL. */
static json_t *gb_job_fetch(const json_t *v, gb_result_lookup_fn lookup, void *ctx)
{
	size_t len = 0;
	char *text = lookup(json_string_value(v), &len, ctx);
	json_t *res = text != NULL ? json_loadb(text, len, 0, NULL) : NULL;

	free(text);
	return res;
}

/* dst[key] = src[key] when dst has none and src has one (q and winding of a parent). */
static void gb_job_inherit(json_t *dst, const json_t *src, const char *key)
{
	if (json_object_get(dst, key) == NULL && json_object_get(src, key) != NULL)
		json_object_set(dst, key, json_object_get(src, key));
}

/*
 * "attractors": {"from_job": id} of a basin spec: replaced by the earlier basin job's
 * periodic, verified attractors as [{"points": [...]}, ...] in its order (so the
 * canonical text, and the id, hold the numbers; the kind verifies them again for this
 * spec's model). A parent without one is a 422 at /attractors/from_job. 0, or p filled.
 */
/* A basin spec's or result's section phase (absent: 0; not a number: NAN, which the
 * spec's parse refuses). */
static double gb_job_phase(const json_t *o)
{
	const json_t *v = json_object_get(o, "phase");

	return v == NULL ? 0 : json_is_number(v) ? json_number_value(v) : NAN;
}

static int gb_job_basin_attractors(json_t *root, gb_result_lookup_fn lookup, void *ctx,
				   gb_problem *p)
{
	json_t *at = json_object_get(root, "attractors"), *res = NULL, *list = NULL, *pa;
	const json_t *v = json_object_get(at, "from_job");
	const char *kind;
	size_t k;
	int rc = -1;

	if (!json_is_object(at) || v == NULL)
		return 0;
	if (gb_job_from_id(v, "/attractors/from_job", p))
		return -1;
	if (json_object_size(at) != 1)
		return gb_problem_set(p, 422, "unknown-field", NULL, "/attractors",
				      "attractors is a list or {\"from_job\": id} alone");
	if (lookup == NULL)
		return gb_problem_set(p, 422, "out-of-range", NULL, "/attractors/from_job",
				      "from_job needs the service's store (gimbal run without "
				      "--no-cache, or POST /v1/jobs)");
	res = gb_job_fetch(v, lookup, ctx);
	kind = json_string_value(json_object_get(res, "kind"));
	pa = json_object_get(res, "attractors");
	if (res != NULL && !isnan(gb_job_phase(root)) && gb_job_phase(root) != gb_job_phase(res)) {
		gb_problem_set(p, 422, "invalid-combination", NULL, "/attractors/from_job",
			       "basin job %.64s maps the section at phase %.17g, this spec at "
			       "phase %.17g: its attractors' points are states of another "
			       "section (give the same phase)", json_string_value(v),
			       gb_job_phase(res), gb_job_phase(root));
		goto out;
	}
	list = json_array();
	if (list == NULL) {
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		goto out;
	}
	for (k = 0; kind != NULL && strcmp(kind, "basin") == 0 && k < json_array_size(pa);
	     k++) {
		const json_t *a = json_array_get(pa, k);
		const char *type = json_string_value(json_object_get(a, "type"));

		if (type == NULL || strcmp(type, "periodic") != 0 ||
		    !json_is_true(json_object_get(a, "verified")))
			continue;
		if (json_array_append_new(list, json_pack("{s:O}", "points",
							  json_object_get(a, "points")))) {
			gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
			goto out;
		}
	}
	if (json_array_size(list) == 0) {
		gb_problem_set(p, 422, "out-of-range", NULL, "/attractors/from_job",
			       "no finished basin job %.64s with a verified periodic attractor "
			       "in this store", json_string_value(v));
		goto out;
	}
	if (json_object_set(root, "attractors", list) != 0) {
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		goto out;
	}
	rc = 0;
out:
	json_decref(list);
	json_decref(res);
	return rc;
}

/*
 * "from_job" of an ihb spec: replaced by the earlier job's coefficients {x1, x2}, and
 * its q and winding where the spec has none. 0, or p filled.
 */
static int gb_job_from_job(json_t *root, gb_result_lookup_fn lookup, void *ctx,
			   gb_problem *p)
{
	const json_t *v = json_object_get(root, "from_job");
	json_t *res = NULL, *coef, *c = NULL;
	int rc = -1;

	if (v == NULL)
		return 0;
	if (gb_job_from_id(v, "/from_job", p))
		return -1;
	if (json_object_get(root, "coefficients") != NULL)
		return gb_problem_set(p, 422, "invalid-combination", NULL, "/from_job",
				      "give from_job or coefficients, not both");
	if (lookup == NULL)
		return gb_problem_set(p, 422, "out-of-range", NULL, "/from_job",
				      "from_job needs the service's store (gimbal run without "
				      "--no-cache, or POST /v1/jobs)");
	res = gb_job_fetch(v, lookup, ctx);
	coef = json_object_get(res, "coefficients");
	if (res == NULL || !json_is_object(coef) || json_object_get(coef, "x1") == NULL ||
	    json_object_get(coef, "x2") == NULL) {
		gb_problem_set(p, 422, "out-of-range", NULL, "/from_job",
			       "no finished ihb job %.64s with coefficients in this store",
			       json_string_value(v));
		goto out;
	}
	c = json_object();
	if (c == NULL || json_object_set(c, "x1", json_object_get(coef, "x1")) ||
	    json_object_set(c, "x2", json_object_get(coef, "x2")) ||
	    json_object_set_new(root, "coefficients", c)) {
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		goto out;
	}
	c = NULL;
	gb_job_inherit(root, res, "q");
	gb_job_inherit(root, res, "winding");
	json_object_del(root, "from_job");
	rc = 0;
out:
	json_decref(c);
	json_decref(res);
	return rc;
}

/*
 * "target": {"from_job": id} of a control spec: replaced by the earlier ihb job's first
 * section point as target.guess, and its q and winding where the target has none (so
 * the canonical text, and the id, hold the numbers). The ihb job should be of the same
 * model: its orbit is then the start of this job's shooting, which converges onto this
 * model's orbit nearby. 0, or p filled.
 */
static int gb_job_control_target(json_t *root, gb_result_lookup_fn lookup, void *ctx,
				 gb_problem *p)
{
	json_t *tg = json_object_get(root, "target"), *res = NULL, *sec, *x0;
	const json_t *v = json_object_get(tg, "from_job");
	int rc = -1;

	if (v == NULL)
		return 0;
	if (gb_job_from_id(v, "/target/from_job", p))
		return -1;
	if (json_object_get(tg, "guess") != NULL)
		return gb_problem_set(p, 422, "invalid-combination", NULL, "/target/from_job",
				      "give from_job or guess, not both");
	if (lookup == NULL)
		return 0;   /* refused by the kind's parser, which says what to give instead */
	res = gb_job_fetch(v, lookup, ctx);
	sec = json_object_get(res, "section");
	x0 = json_array_get(sec, 0);
	if (res == NULL || !json_is_array(x0) || json_array_size(x0) != 3 ||
	    strcmp(json_string_value(json_object_get(res, "kind")) ?
		   json_string_value(json_object_get(res, "kind")) : "", "ihb") != 0) {
		gb_problem_set(p, 422, "out-of-range", NULL, "/target/from_job",
			       "no finished ihb job %.64s with a section point in this store",
			       json_string_value(v));
		goto out;
	}
	if (json_object_set(tg, "guess", x0) != 0) {
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		goto out;
	}
	gb_job_inherit(tg, res, "q");
	gb_job_inherit(tg, res, "winding");
	json_object_del(tg, "from_job");
	rc = 0;
out:
	json_decref(res);
	return rc;
}

gb_job *gb_job_parse(const char *text, size_t len, gb_problem *p)
{
	return gb_job_parse_ex(text, len, NULL, NULL, p);
}

gb_job *gb_job_parse_ex(const char *text, size_t len, gb_result_lookup_fn lookup,
			void *ctx, gb_problem *p)
{
	json_t *root = gb_job_load(text, len, p);
	gb_job *job = NULL;
	gb_strbuf b;
	int rc = -1;

	gb_strbuf_init(&b);
	if (root == NULL)
		goto cleanup;
	job = calloc(1, sizeof *job);
	if (job == NULL) {
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		goto cleanup;
	}
	job->kind = gb_job_parse_kind(root, p);
	if (job->kind == NULL)
		goto cleanup;
	if (strcmp(job->kind->name, "basin") == 0 &&
	    gb_job_basin_attractors(root, lookup, ctx, p))
		goto cleanup;
	if (strcmp(job->kind->name, "ihb") == 0 && gb_job_from_job(root, lookup, ctx, p))
		goto cleanup;
	if (strcmp(job->kind->name, "control") == 0 &&
	    gb_job_control_target(root, lookup, ctx, p))
		goto cleanup;
	job->spec = calloc(1, job->kind->spec_size);
	if (job->spec == NULL) {
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		goto cleanup;
	}
	if (job->kind->parse(root, job->spec, p))
		goto cleanup;
	gb_desc_canonical(job->kind->fields, job->kind->name, job->spec, &b);
	job->canonical = gb_strbuf_take(&b, &job->canonical_len);
	if (job->canonical == NULL) {
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		goto cleanup;
	}
	rc = 0;
cleanup:
	gb_strbuf_clear(&b);
	json_decref(root);
	if (rc != 0) {
		gb_job_free(job);
		job = NULL;
	}
	return job;
}

void gb_job_free(gb_job *job)
{
	if (job == NULL)
		return;
	if (job->spec != NULL && job->kind != NULL && job->kind->clear != NULL)
		job->kind->clear(job->spec);
	free(job->spec);
	free(job->canonical);
	free(job);
}

const char *gb_job_kind(const gb_job *job)
{
	return job->kind->name;
}

const char *gb_job_canonical(const gb_job *job)
{
	return job->canonical;
}

size_t gb_job_canonical_len(const gb_job *job)
{
	return job->canonical_len;
}

char *gb_job_id_input(const gb_job *job)
{
	const char *version = gb_core_version();
	size_t nv = strlen(version);
	char *s = malloc(job->canonical_len + 1 + nv + 1);

	if (s == NULL)
		return NULL;
	memcpy(s, job->canonical, job->canonical_len);
	s[job->canonical_len] = '\n';
	memcpy(s + job->canonical_len + 1, version, nv + 1);
	return s;
}

size_t gb_job_ntasks(const gb_job *job)
{
	return job->kind->ntasks != NULL ? job->kind->ntasks(job->spec) : 1;
}

int gb_job_shared_progress(const gb_job *job)
{
	return job->kind->shared_progress;
}

/* The progress pair a kind's task gets when there is a sink: the caller's, and the sink
 * (gb_report_item and gb_report_stage know it by gb_report_progress). */
typedef struct gb_report {
	gb_progress_fn fn;           /* the caller's (may be NULL) */
	void *ctx;
	const gb_task_sink *sink;    /* never NULL */
	const gb_job *job;           /* whose task runs */
} gb_report;

static int gb_report_progress(double f, void *ctx)
{
	const gb_report *r = ctx;

	return r->fn != NULL ? r->fn(f, r->ctx) : 0;
}

void gb_report_item(gb_progress_fn progress, void *ctx, const json_t *item)
{
	const gb_report *r = ctx;
	char *text;

	if (progress != gb_report_progress || r->sink->item == NULL || item == NULL)
		return;
	text = json_dumps(item, JSON_COMPACT | JSON_REAL_PRECISION(17));
	if (text != NULL)
		r->sink->item(text, strlen(text), r->sink->ctx);
	free(text);
}

void gb_report_stage(gb_progress_fn progress, void *ctx, const char *stage,
		     const char *param, double value)
{
	const gb_report *r = ctx;

	if (progress == gb_report_progress && r->sink->stage != NULL)
		r->sink->stage(stage, param, value, r->sink->ctx);
}

void gb_report_period(gb_progress_fn progress, void *ctx, double period)
{
	const gb_report *r = ctx;

	if (progress == gb_report_progress && r->sink->period != NULL)
		r->sink->period(period >= 0 ? period : -1, r->sink->ctx);
}

void gb_report_core_stage(const char *stage, double period, void *to)
{
	const gb_report_to *t = to;

	gb_report_stage(t->progress, t->ctx, stage, NULL, 0);
	gb_report_period(t->progress, t->ctx, period);
}

void gb_job_report_task(const gb_job *job, size_t i, const void *out,
			const gb_task_sink *sink)
{
	gb_report rep = { NULL, NULL, sink, job };

	if (sink != NULL && job->kind->report_task != NULL)
		job->kind->report_task(job->spec, i, out, gb_report_progress, &rep);
}

void gb_report_unit(gb_progress_fn progress, void *ctx, size_t i, const void *payload,
		    size_t len)
{
	const gb_report *r = ctx;
	gb_wire w;

	if (progress != gb_report_progress || r->sink->unit == NULL || r->job == NULL)
		return;
	gb_wire_init(&w);
	gb_wire_own_head(r->job->kind, &w);
	gb_wire_put(&w, payload, len);
	if (!w.failed)
		r->sink->unit(i, w.s, w.len, r->sink->ctx);
	gb_wire_clear(&w);
}

int gb_report_wants_rows(gb_progress_fn progress, void *ctx)
{
	const gb_report *r = ctx;

	return progress == gb_report_progress && r->sink->unit != NULL && r->job != NULL;
}

void gb_report_row(gb_progress_fn progress, void *ctx, size_t key, const void *bytes,
		   size_t len)
{
	const gb_report *r = ctx;

	if (gb_report_wants_rows(progress, ctx))
		r->sink->unit(key, bytes, len, r->sink->ctx);
}

double gb_report_ckpt_every(gb_progress_fn progress, void *ctx)
{
	const gb_report *r = ctx;

	if (progress != gb_report_progress || r->sink->checkpoint == NULL)
		return 0;
	return r->sink->checkpoint_every_s > 0 ? r->sink->checkpoint_every_s
					       : GB_CHECKPOINT_EVERY_S;
}

void gb_report_checkpoint(gb_progress_fn progress, void *ctx, const void *bytes, size_t len)
{
	const gb_report *r = ctx;

	if (progress == gb_report_progress && r->sink->checkpoint != NULL)
		r->sink->checkpoint(bytes, len, r->sink->ctx);
}

const void *gb_report_resume(gb_progress_fn progress, void *ctx, size_t *len)
{
	const gb_report *r = ctx;

	*len = 0;
	if (progress != gb_report_progress || r->sink->resume == NULL)
		return NULL;
	*len = r->sink->resume_len;
	return r->sink->resume;
}

void gb_report_note(gb_progress_fn progress, void *ctx, const char *fmt, ...)
{
	const gb_report *r = ctx;
	char text[512];
	va_list ap;

	if (progress != gb_report_progress || r->sink->note == NULL)
		return;
	va_start(ap, fmt);
	vsnprintf(text, sizeof text, fmt, ap);
	va_end(ap);
	r->sink->note(text, r->sink->ctx);
}

gb_status gb_job_run_task(const gb_job *job, size_t i, gb_progress_fn progress, void *ctx,
			  gb_task_result **out, gb_problem *p)
{
	return gb_job_run_task_sink(job, i, progress, ctx, NULL, out, p);
}

gb_status gb_job_run_task_sink(const gb_job *job, size_t i, gb_progress_fn progress,
			       void *ctx, const gb_task_sink *sink, gb_task_result **out,
			       gb_problem *p)
{
	gb_report rep = { progress, ctx, sink, job };
	gb_task_result *r;
	gb_status rc;

	*out = NULL;
	if (i >= gb_job_ntasks(job)) {
		gb_problem_set(p, 500, "job-failed", NULL, "", "no task %zu", i);
		return GB_EINVAL;
	}
	r = calloc(1, sizeof *r);
	if (r == NULL) {
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		return GB_ENOMEM;
	}
	r->kind = job->kind;
	if (sink != NULL)
		rc = job->kind->run_task(job->spec, i, gb_report_progress, &rep, &r->data, p);
	else
		rc = job->kind->run_task(job->spec, i, progress, ctx, &r->data, p);
	if (rc != GB_OK) {
		free(r);
		return rc;
	}
	*out = r;
	return GB_OK;
}

const gb_kind *gb_job_kind_of(const gb_job *job)
{
	return job->kind;
}

const void *gb_job_spec_of(const gb_job *job)
{
	return job->spec;
}

void *gb_task_result_data(gb_task_result *r)
{
	return r->data;
}

gb_status gb_task_result_wrap(const gb_job *job, void *data, gb_task_result **out)
{
	gb_task_result *r = calloc(1, sizeof *r);

	*out = NULL;
	if (r == NULL) {
		job->kind->free_task(data);
		return GB_ENOMEM;
	}
	r->kind = job->kind;
	r->data = data;
	*out = r;
	return GB_OK;
}

void gb_task_result_free(gb_task_result *r)
{
	if (r == NULL)
		return;
	if (r->data != NULL)
		r->kind->free_task(r->data);
	free(r);
}

gb_status gb_job_reduce(const gb_job *job, gb_task_result *const *results, char **result,
			size_t *len, gb_problem *p)
{
	size_t i, n = gb_job_ntasks(job), dummy = 0;
	void **outs = malloc(n * sizeof *outs);
	gb_status rc;

	*result = NULL;
	if (len == NULL)
		len = &dummy;
	*len = 0;
	if (outs == NULL) {
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		return GB_ENOMEM;
	}
	for (i = 0; i < n; i++)
		outs[i] = results[i]->data;
	rc = job->kind->reduce(job->spec, outs, n, result, len, p);
	free(outs);
	return rc;
}

/* Progress of task i of n, mapped into the job's [0, 1] (a crew's tasks report the job's
 * fraction already: passed on, never below the largest so far). */
typedef struct task_prog {
	gb_progress_fn fn;   /* the caller's */
	void *ctx;
	size_t i, n;
	int shared;          /* gb_job_shared_progress */
	double max;          /* shared: the largest fraction passed on */
} task_prog;

static int task_progress(double f, void *ctx)
{
	task_prog *t = ctx;

	if (t->shared) {
		if (f > t->max)
			t->max = f;
		return t->fn(t->max, t->ctx);
	}
	return t->fn((double)t->i / (double)t->n + f / (double)t->n, t->ctx);
}

gb_status gb_job_run(const gb_job *job, gb_progress_fn progress, void *ctx, char **result,
		     size_t *len, gb_problem *p)
{
	return gb_job_run_sink(job, progress, ctx, NULL, result, len, p);
}

gb_status gb_job_run_sink(const gb_job *job, gb_progress_fn progress, void *ctx,
			  const gb_task_sink *sink, char **result, size_t *len, gb_problem *p)
{
	size_t i, n = gb_job_ntasks(job), dummy = 0;
	gb_task_result **res = calloc(n, sizeof *res);
	task_prog tp = { progress, ctx, 0, n, gb_job_shared_progress(job), 0 };
	gb_status rc = GB_OK;

	*result = NULL;
	if (len == NULL)
		len = &dummy;
	*len = 0;
	if (res == NULL) {
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		return GB_ENOMEM;
	}
	for (i = 0; i < n && rc == GB_OK; i++) {
		tp.i = i;
		rc = gb_job_run_task_sink(job, i, progress ? task_progress : NULL, &tp, sink,
					  &res[i], p);
	}
	if (rc == GB_OK)
		rc = gb_job_reduce(job, res, result, len, p);
	for (i = 0; i < n; i++)
		gb_task_result_free(res[i]);
	free(res);
	return rc;
}
