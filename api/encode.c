/*
 * encode.c: building result documents with Jansson.
 *
 * json_real() returns NULL for a non-finite value, and json_array_append_new() with NULL
 * fails without a trace: an unchecked append silently drops the element and shifts every
 * later one. So every number goes through these helpers, which check it first and turn a
 * non-finite value into an error that names its place ("non-finite value at /x/123/1").
 * A result is either complete and finite, or not produced at all.
 */
#include "api/internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static gb_status gb_enc_fail(gb_problem *p, gb_status s, const char *where)
{
	if (s == GB_ENONFINITE)
		gb_problem_set(p, 500, "job-failed", NULL, "", "non-finite value at %s", where);
	else
		gb_problem_set(p, 500, "job-failed", NULL, "",
			       "out of memory while encoding the result (at %s)", where);
	return s;
}

gb_status gb_enc_set_new(json_t *obj, const char *base, const char *key, json_t *v,
			 gb_problem *p)
{
	char where[sizeof p->pointer];

	/* json_object_set_new takes the reference even when it fails (or v is NULL). */
	if (json_object_set_new(obj, key, v) == 0)
		return GB_OK;
	gb_pointer_join(where, sizeof where, base, key);
	return gb_enc_fail(p, GB_ENOMEM, where);
}

gb_status gb_enc_set_real(json_t *obj, const char *base, const char *key, double v,
			  gb_problem *p)
{
	char where[sizeof p->pointer];

	if (!isfinite(v)) {
		gb_pointer_join(where, sizeof where, base, key);
		return gb_enc_fail(p, GB_ENONFINITE, where);
	}
	return gb_enc_set_new(obj, base, key, json_real(v), p);
}

/* arr[i] = v (appended), for an array whose pointer is base. */
static gb_status gb_enc_append_real(json_t *arr, const char *base, size_t i, double v,
				    gb_problem *p)
{
	char where[sizeof p->pointer];
	gb_status s = GB_ENONFINITE;

	if (isfinite(v)) {
		if (json_array_append_new(arr, json_real(v)) == 0)
			return GB_OK;
		s = GB_ENOMEM;
	}
	gb_pointer_index(where, sizeof where, base, i);
	return gb_enc_fail(p, s, where);
}

gb_status gb_enc_reals(const double *v, size_t n, const char *base, json_t **out,
		       gb_problem *p)
{
	json_t *arr = json_array();
	gb_status rc = GB_OK;
	size_t i;

	if (arr == NULL) {
		rc = gb_enc_fail(p, GB_ENOMEM, base);
		goto cleanup;
	}
	for (i = 0; i < n && rc == GB_OK; i++)
		rc = gb_enc_append_real(arr, base, i, v[i], p);
cleanup:
	if (rc != GB_OK) {
		json_decref(arr);
		arr = NULL;
	}
	*out = arr;
	return rc;
}

gb_status gb_enc_rows3(const double *v, size_t n, const char *base, json_t **out,
		       gb_problem *p)
{
	char row_ptr[sizeof p->pointer];
	json_t *arr = json_array(), *row;
	gb_status rc = GB_OK;
	size_t i;

	if (arr == NULL) {
		rc = gb_enc_fail(p, GB_ENOMEM, base);
		goto cleanup;
	}
	for (i = 0; i < n && rc == GB_OK; i++) {
		gb_pointer_index(row_ptr, sizeof row_ptr, base, i);
		rc = gb_enc_reals(v + 3 * i, 3, row_ptr, &row, p);
		if (rc == GB_OK && json_array_append_new(arr, row) != 0)
			rc = gb_enc_fail(p, GB_ENOMEM, row_ptr);
	}
cleanup:
	if (rc != GB_OK) {
		json_decref(arr);
		arr = NULL;
	}
	*out = arr;
	return rc;
}

gb_status gb_enc_dump(const json_t *doc, char **text, size_t *len, gb_problem *p)
{
	char *s = json_dumps(doc, JSON_COMPACT | JSON_REAL_PRECISION(17));
	char *grown = NULL;
	size_t n = 0;

	if (s == NULL)
		goto cleanup;
	n = strlen(s);
	grown = realloc(s, n + 2);
	if (grown == NULL)
		goto cleanup;
	s = NULL;  /* now owned by grown */
	grown[n] = '\n';
	grown[n + 1] = '\0';
	*text = grown;
	*len = n + 1;
cleanup:
	free(s);
	if (grown == NULL)
		return gb_enc_fail(p, GB_ENOMEM, "the document root");
	return GB_OK;
}

gb_status gb_enc_set_reals(json_t *obj, const char *base, const char *key, const double *v,
			   size_t n, gb_problem *p)
{
	char ptr[sizeof p->pointer];
	json_t *a = NULL;
	gb_status rc;

	gb_pointer_join(ptr, sizeof ptr, base, key);
	rc = gb_enc_reals(v, n, ptr, &a, p);
	return rc == GB_OK ? gb_enc_set_new(obj, base, key, a, p) : rc;
}
