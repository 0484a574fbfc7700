/*
 * stage.c: the reduce of a job's units in stages (api.h gb_job_stage_*), the kind's
 * stage_* functions behind the job: the units' headers are checked here (wire.c), a
 * task's bytes are the kind's own (basin: core/basin_bytes.inc's settle task output).
 * The same bytes recorded by the daemon's run of the job (its rounds inside its tasks)
 * come back through gb_job_rounds_preload.
 */
#include "api/desc.h"

#include <stdlib.h>

static const gb_kind *gb_stage_kind(const gb_job *job)
{
	const gb_kind *k = gb_job_kind_of(job);

	return k->stage_begin != NULL ? k : NULL;
}

static gb_status gb_stage_none(gb_problem *p)
{
	gb_problem_set(p, 500, "job-failed", NULL, "", "this job has no staged reduce");
	return GB_EINVAL;
}

int gb_job_staged(const gb_job *job)
{
	return gb_stage_kind(job) != NULL && gb_job_nunits(job) > 1;
}

size_t gb_job_rounds_preload(const gb_job *job, size_t n, const size_t *keys,
			     const unsigned char *const *bytes, const size_t *lens)
{
	const gb_kind *k = gb_stage_kind(job);

	if (k == NULL || k->preload_rounds == NULL || !gb_job_staged(job) || n == 0)
		return 0;
	return k->preload_rounds(gb_job_spec_of(job), n, keys, bytes, lens);
}

gb_status gb_job_stage_begin(const gb_job *job, const unsigned char *const *bytes,
			     const size_t *lens, gb_problem *p)
{
	const gb_kind *k = gb_stage_kind(job);
	size_t n = gb_job_nunits(job);
	gb_wire_rd *r = NULL;
	gb_status rc;

	if (k == NULL || !gb_job_staged(job))
		return gb_stage_none(p);
	rc = gb_wire_units_open(job, n, bytes, lens, &r, p);
	if (rc == GB_OK)
		rc = k->stage_begin(gb_job_spec_of(job), r, n, p);
	free(r);
	return rc;
}

size_t gb_job_stage_tasks(const gb_job *job)
{
	const gb_kind *k = gb_stage_kind(job);

	return k != NULL ? k->stage_tasks(gb_job_spec_of(job)) : 0;
}

gb_status gb_job_stage_run(const gb_job *job, size_t k, unsigned char **bytes, size_t *len,
			   gb_problem *p)
{
	const gb_kind *kd = gb_stage_kind(job);
	gb_status rc;
	gb_wire w;

	*bytes = NULL;
	*len = 0;
	if (kd == NULL)
		return gb_stage_none(p);
	gb_wire_init(&w);
	rc = kd->stage_run(gb_job_spec_of(job), k, &w, p);
	if (rc == GB_OK && w.failed) {
		rc = GB_ENOMEM;
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory while encoding "
			       "task %zu of the round", k);
	}
	if (rc != GB_OK) {
		gb_wire_clear(&w);
		return rc;
	}
	*bytes = w.s;
	*len = w.len;
	return GB_OK;
}

gb_status gb_job_stage_load(const gb_job *job, size_t k, const unsigned char *bytes,
			    size_t len, gb_problem *p)
{
	const gb_kind *kd = gb_stage_kind(job);

	return kd != NULL ? kd->stage_load(gb_job_spec_of(job), k, bytes, len, p)
			  : gb_stage_none(p);
}

gb_status gb_job_stage_reduce(const gb_job *job, gb_problem *p)
{
	const gb_kind *k = gb_stage_kind(job);

	return k != NULL ? k->stage_reduce(gb_job_spec_of(job), p) : gb_stage_none(p);
}

gb_status gb_job_stage_finish(const gb_job *job, char **result, size_t *len, gb_problem *p)
{
	const gb_kind *k = gb_stage_kind(job);
	size_t dummy = 0;

	*result = NULL;
	if (len == NULL)
		len = &dummy;
	*len = 0;
	return k != NULL ? k->stage_finish(gb_job_spec_of(job), gb_job_ntasks(job), result, len,
					   p)
			 : gb_stage_none(p);
}

void gb_job_stage_abort(const gb_job *job)
{
	const gb_kind *k = gb_stage_kind(job);

	if (k != NULL)
		k->stage_abort(gb_job_spec_of(job));
}
