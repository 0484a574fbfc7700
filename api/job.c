/*
 * job.c: the public face of the api layer (api.h). A job is parsed once from JSON text:
 * its kind is checked, the kind's spec validated with defaults filled, and the canonical
 * text written. After gb_job_parse returns, nothing in a gb_job changes, so threads may
 * share one (the server's HTTP thread parses, a worker runs).
 */
#include "api/internal.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/version.h"

const char *const gb_job_kinds[] = {"simulate", NULL};

/* Kinds of the HTTP contract (API.md) that this build does not run yet. */
static const char *const gb_job_kinds_future[] = {
	"bifurcation", "lyapunov", "ihb", "basin", "control", "stability", NULL
};

struct gb_job {
	const char *kind;        /* an entry of gb_job_kinds (static storage) */
	gb_simulate_job sim;     /* the validated spec, for kind "simulate" */
	char *canonical;         /* canonical text, NUL-terminated, malloc'd */
	size_t canonical_len;    /* its length in bytes */
};

/* "a, b, c" of the kinds this build runs, for messages. */
static void gb_job_kind_list(char *buf, size_t size)
{
	size_t i, n = 0;

	buf[0] = '\0';
	for (i = 0; gb_job_kinds[i] != NULL && n < size; i++)
		n += (size_t)snprintf(buf + n, size - n, "%s%s", i ? ", " : "", gb_job_kinds[i]);
}

/* The kind of root, from gb_job_kinds; NULL with p filled when it is missing or unknown. */
static const char *gb_job_parse_kind(const json_t *root, gb_problem *p)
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
	for (i = 0; gb_job_kinds[i] != NULL; i++)
		if (strcmp(s, gb_job_kinds[i]) == 0)
			return gb_job_kinds[i];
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

/* The text as a JSON object, or NULL with p filled (400, or 500 on allocation failure). */
static json_t *gb_job_load(const char *text, size_t len, gb_problem *p)
{
	json_error_t err;
	json_t *root;

	root = json_loadb(text ? text : "", text ? len : 0, JSON_REJECT_DUPLICATES |
			  JSON_DECODE_INT_AS_REAL, &err);
	if (root == NULL) {
		if (json_error_code(&err) == json_error_out_of_memory)
			gb_problem_set(p, 500, "out-of-memory", NULL, "",
				       "out of memory while reading the job spec");
		else
			gb_problem_set(p, 400, "invalid-json", NULL, "",
				       "%s (line %d, column %d)", err.text, err.line,
				       err.column);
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

gb_job *gb_job_parse(const char *text, size_t len, gb_problem *p)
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
	/* gb_job_kinds holds "simulate" only; a new kind adds its branch here. */
	if (gb_simulate_job_parse(root, &job->sim, p))
		goto cleanup;
	gb_simulate_job_canonical(&job->sim, &b);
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
	free(job->canonical);
	free(job);
}

const char *gb_job_kind(const gb_job *job)
{
	return job->kind;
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

gb_status gb_job_run(const gb_job *job, gb_progress_fn progress, void *ctx, char **result,
		     size_t *len, gb_problem *p)
{
	size_t n = 0;

	*result = NULL;
	if (len == NULL)
		len = &n;
	*len = 0;
	return gb_simulate_job_run(&job->sim, progress, ctx, result, len, p);
}
