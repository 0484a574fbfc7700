/*
 * wire.c: task outputs as bytes, and the job's work as portable units (api.h,
 * gb_job_nunits): what `gimbal run --mpi` sends between ranks and records per task in
 * the store so that a restarted run redoes only unfinished tasks.
 *
 * Format. A kind's encode_task writes its task output as the raw bytes of its C structs
 * followed by the arrays they point to (pointers inside the raw bytes are meaningless
 * and replaced on decode). Raw bytes are exact (every double bit for bit, so the reduce
 * of decoded outputs gives the bytes of the reduce of the originals) and cheap, and are
 * valid because every rank runs the same binary (SCALE.md: same flags and binary
 * everywhere); the unit starts with a header (magic, the kind's index in the table and
 * sizeof of its output struct) so that outputs of another build are refused, never
 * misread. Decoding checks every count against the bytes left and the spec (a task's
 * value count, a row's length), so a truncated or foreign unit is an error.
 *
 * A kind with units of its own (gb_kind.nunits: basin, whose crew tasks share one
 * computation in memory) has those: unit i is written by its run_unit after the same
 * header (tagged with its unit_size) and its reduce_units does the rest of the job from
 * all of them (basin: the node images in slabs, then the map and the settling where the
 * reduce runs). A kind without either (simulate, ihb: one task), or whose nunits is 0
 * for this spec (a basin job without node images: direct, lazy), is one unit: the whole
 * job run by gb_job_run, whose output is the result text itself and whose reduce is a
 * copy.
 */
#include "api/desc.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define GB_WIRE_MAGIC 0x31544247u   /* "GBT1" little-endian */
#define GB_WIRE_MAX ((size_t)1 << 31) /* bytes of one unit at most */

void gb_wire_init(gb_wire *w)
{
	memset(w, 0, sizeof *w);
}

void gb_wire_clear(gb_wire *w)
{
	free(w->s);
	memset(w, 0, sizeof *w);
}

void gb_wire_put(gb_wire *w, const void *p, size_t n)
{
	if (w->failed || n == 0)
		return;
	if (n > GB_WIRE_MAX - w->len) {
		w->failed = 1;
		return;
	}
	if (w->len + n > w->cap) {
		size_t cap = w->cap ? w->cap : 256;
		unsigned char *s;

		while (cap < w->len + n)
			cap = cap > GB_WIRE_MAX / 2 ? GB_WIRE_MAX : 2 * cap;
		s = realloc(w->s, cap);
		if (s == NULL) {
			w->failed = 1;
			return;
		}
		w->s = s;
		w->cap = cap;
	}
	memcpy(w->s + w->len, p, n);
	w->len += n;
}

int gb_wire_get(gb_wire_rd *r, void *p, size_t n)
{
	if (r->failed || n > r->len - r->at) {
		r->failed = 1;
		return -1;
	}
	memcpy(p, r->s + r->at, n);
	r->at += n;
	return 0;
}

int gb_wire_has(const gb_wire_rd *r, size_t count, size_t size)
{
	return !r->failed && size != 0 && count <= (r->len - r->at) / size;
}

/* The kind's index in gb_kind_table (for the header). */
static uint32_t gb_wire_kind_ix(const gb_kind *k)
{
	uint32_t i;

	for (i = 0; gb_kind_table[i] != NULL; i++)
		if (gb_kind_table[i] == k)
			return i;
	return UINT32_MAX;
}

/* The kind's own units of this job (0: none). */
static size_t gb_wire_own_units(const gb_job *job)
{
	const gb_kind *k = gb_job_kind_of(job);

	return k->nunits != NULL ? k->nunits(gb_job_spec_of(job)) : 0;
}

size_t gb_job_nunits(const gb_job *job)
{
	const gb_kind *k = gb_job_kind_of(job);
	size_t n = gb_wire_own_units(job);

	if (n > 0)
		return n;
	return k->encode_task != NULL ? gb_job_ntasks(job) : 1;
}

int gb_job_units_are_tasks(const gb_job *job)
{
	return gb_wire_own_units(job) == 0 && gb_job_kind_of(job)->encode_task != NULL;
}

/* The unit header: magic, the kind's index, the tag of its outputs. */
static void gb_wire_head(const gb_kind *k, uint32_t tag, gb_wire *w)
{
	uint32_t head[3] = { GB_WIRE_MAGIC, gb_wire_kind_ix(k), tag };

	gb_wire_put(w, head, sizeof head);
}

void gb_wire_own_head(const gb_kind *k, gb_wire *w)
{
	gb_wire_head(k, (uint32_t)k->unit_size, w);
}

/* Read and check the header; 0, or -1. */
static int gb_wire_head_ok(const gb_kind *k, uint32_t tag, gb_wire_rd *r)
{
	uint32_t head[3];

	return gb_wire_get(r, head, sizeof head) || head[0] != GB_WIRE_MAGIC ||
	       head[1] != gb_wire_kind_ix(k) || head[2] != tag ? -1 : 0;
}

/* Unit i of a kind with units of its own. */
static gb_status gb_wire_run_own(const gb_job *job, size_t i, gb_progress_fn progress,
				 void *ctx, unsigned char **bytes, size_t *len, gb_problem *p)
{
	const gb_kind *k = gb_job_kind_of(job);
	gb_status rc;
	gb_wire w;

	gb_wire_init(&w);
	gb_wire_head(k, (uint32_t)k->unit_size, &w);
	rc = k->run_unit(gb_job_spec_of(job), i, progress, ctx, &w, p);
	if (rc == GB_OK && w.failed) {
		rc = GB_ENOMEM;
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory while encoding "
			       "unit %zu", i);
	}
	if (rc != GB_OK) {
		gb_wire_clear(&w);
		return rc;
	}
	*bytes = w.s;
	*len = w.len;
	return GB_OK;
}

gb_status gb_wire_units_open(const gb_job *job, size_t n, const unsigned char *const *bytes,
			     const size_t *lens, gb_wire_rd **out, gb_problem *p)
{
	const gb_kind *k = gb_job_kind_of(job);
	gb_wire_rd *r = calloc(n ? n : 1, sizeof *r);
	size_t i;

	*out = NULL;
	if (r == NULL) {
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		return GB_ENOMEM;
	}
	for (i = 0; i < n; i++) {
		r[i] = (gb_wire_rd){ bytes[i], lens[i], 0, 0 };
		if (gb_wire_head_ok(k, (uint32_t)k->unit_size, &r[i]) != 0) {
			gb_problem_set(p, 500, "job-failed", NULL, "", "the output of unit %zu is "
				       "not one of this build's %s units (corrupt, or from another "
				       "build)", i, k->name);
			free(r);
			return GB_EINVAL;
		}
	}
	*out = r;
	return GB_OK;
}

/* The result of a kind with units of its own from its n units' bytes. */
static gb_status gb_wire_reduce_own(const gb_job *job, size_t n,
				    const unsigned char *const *bytes, const size_t *lens,
				    char **result, size_t *len, gb_problem *p)
{
	const gb_kind *k = gb_job_kind_of(job);
	gb_wire_rd *r = NULL;
	gb_status rc = gb_wire_units_open(job, n, bytes, lens, &r, p);

	if (rc == GB_OK)
		rc = k->reduce_units(gb_job_spec_of(job), gb_job_ntasks(job), r, n, result, len,
				     p);
	free(r);
	return rc;
}

size_t gb_job_units_preload(const gb_job *job, const unsigned char *const *bytes,
			    const size_t *lens)
{
	const gb_kind *k = gb_job_kind_of(job);
	size_t n = gb_wire_own_units(job), i, kept;
	gb_wire_rd *r;

	if (n == 0 || k->preload_units == NULL)
		return 0;
	r = calloc(n, sizeof *r);
	if (r == NULL)
		return 0;
	for (i = 0; i < n; i++) {
		gb_wire_rd t = { bytes[i], lens[i], 0, 0 };

		if (bytes[i] != NULL && gb_wire_head_ok(k, (uint32_t)k->unit_size, &t) == 0)
			r[i] = t;
	}
	kept = k->preload_units(gb_job_spec_of(job), r, n);
	free(r);
	return kept;
}

gb_status gb_job_run_unit(const gb_job *job, size_t i, gb_progress_fn progress, void *ctx,
			  unsigned char **bytes, size_t *len, gb_problem *p)
{
	return gb_job_run_unit_sink(job, i, progress, ctx, NULL, bytes, len, p);
}

gb_status gb_job_run_unit_sink(const gb_job *job, size_t i, gb_progress_fn progress,
			       void *ctx, const gb_task_sink *sink, unsigned char **bytes,
			       size_t *len, gb_problem *p)
{
	const gb_kind *k = gb_job_kind_of(job);
	gb_task_result *r = NULL;
	uint32_t head[3];
	gb_status rc;
	gb_wire w;

	*bytes = NULL;
	*len = 0;
	if (gb_wire_own_units(job) > 0) {
		if (i >= gb_wire_own_units(job)) {
			gb_problem_set(p, 500, "job-failed", NULL, "", "no unit %zu", i);
			return GB_EINVAL;
		}
		return gb_wire_run_own(job, i, progress, ctx, bytes, len, p);
	}
	if (k->encode_task == NULL) {
		char *text = NULL;

		if (i != 0) {
			gb_problem_set(p, 500, "job-failed", NULL, "", "no unit %zu", i);
			return GB_EINVAL;
		}
		rc = gb_job_run_sink(job, progress, ctx, sink, &text, len, p);
		*bytes = (unsigned char *)text;
		return rc;
	}
	rc = gb_job_run_task_sink(job, i, progress, ctx, sink, &r, p);
	if (rc != GB_OK)
		return rc;
	gb_wire_init(&w);
	head[0] = GB_WIRE_MAGIC;
	head[1] = gb_wire_kind_ix(k);
	head[2] = (uint32_t)k->task_size;
	gb_wire_put(&w, head, sizeof head);
	rc = k->encode_task(gb_job_spec_of(job), gb_task_result_data(r), &w);
	gb_task_result_free(r);
	if (rc == GB_OK && w.failed)
		rc = GB_ENOMEM;
	if (rc != GB_OK) {
		gb_wire_clear(&w);
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory while encoding "
			       "task %zu", i);
		return rc;
	}
	*bytes = w.s;
	*len = w.len;
	return GB_OK;
}

gb_status gb_job_unit_items(const gb_job *job, size_t i, const unsigned char *bytes,
			    size_t len, const gb_task_sink *sink)
{
	const gb_kind *k = gb_job_kind_of(job);
	gb_wire_rd r = { bytes, len, 0, 0 };
	uint32_t head[3];
	void *out = NULL;
	gb_status rc;

	if (!gb_job_units_are_tasks(job) || k->report_task == NULL || sink == NULL ||
	    sink->item == NULL)
		return GB_OK;
	if (i >= gb_job_ntasks(job) || gb_wire_get(&r, head, sizeof head) ||
	    head[0] != GB_WIRE_MAGIC || head[1] != gb_wire_kind_ix(k) ||
	    head[2] != (uint32_t)k->task_size)
		return GB_EINVAL;
	rc = k->decode_task(gb_job_spec_of(job), i, &r, &out);
	if (rc == GB_OK && (r.failed || r.at != r.len))
		rc = GB_EINVAL;
	if (rc == GB_OK)
		gb_job_report_task(job, i, out, sink);
	if (out != NULL)
		k->free_task(out);
	return rc;
}

gb_status gb_job_reduce_units(const gb_job *job, const unsigned char *const *bytes,
			      const size_t *lens, char **result, size_t *len, gb_problem *p)
{
	const gb_kind *k = gb_job_kind_of(job);
	size_t i, n = gb_job_nunits(job), dummy = 0;
	gb_task_result **res;
	gb_status rc = GB_OK;

	*result = NULL;
	if (len == NULL)
		len = &dummy;
	*len = 0;
	if (gb_wire_own_units(job) > 0)
		return gb_wire_reduce_own(job, n, bytes, lens, result, len, p);
	if (k->encode_task == NULL) {
		*result = malloc(lens[0] + 1);
		if (*result == NULL)
			goto nomem;
		memcpy(*result, bytes[0], lens[0]);
		(*result)[lens[0]] = '\0';
		*len = lens[0];
		return GB_OK;
	}
	res = calloc(n, sizeof *res);
	if (res == NULL)
		goto nomem;
	for (i = 0; i < n && rc == GB_OK; i++) {
		gb_wire_rd r = { bytes[i], lens[i], 0, 0 };
		uint32_t head[3];
		void *out = NULL;

		if (gb_wire_get(&r, head, sizeof head) || head[0] != GB_WIRE_MAGIC ||
		    head[1] != gb_wire_kind_ix(k) || head[2] != (uint32_t)k->task_size) {
			rc = GB_EINVAL;
		} else {
			rc = k->decode_task(gb_job_spec_of(job), i, &r, &out);
			if (rc == GB_OK && (r.failed || r.at != r.len)) {
				k->free_task(out);
				rc = GB_EINVAL;
			}
		}
		if (rc == GB_OK)
			rc = gb_task_result_wrap(job, out, &res[i]);
		if (rc == GB_EINVAL)
			gb_problem_set(p, 500, "job-failed", NULL, "", "the output of task %zu is "
				       "not one of this build's %s tasks (corrupt, or from another "
				       "build)", i, k->name);
		else if (rc != GB_OK)
			gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
	}
	if (rc == GB_OK)
		rc = gb_job_reduce(job, res, result, len, p);
	for (i = 0; i < n; i++)
		gb_task_result_free(res[i]);
	free(res);
	return rc;
nomem:
	gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
	return GB_ENOMEM;
}
