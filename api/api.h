/*
 * api.h: JSON <-> core. The only layer that knows JSON; the daemon and `gimbal run` both
 * go through these functions, so they produce byte-identical results.
 *
 *   gb_job_parse     JSON text -> validated job (defaults filled, physics checked);
 *                    a bad spec gives a gb_problem naming the field by JSON pointer
 *   gb_job_canonical the canonical text of the spec: keys sorted, defaults written out,
 *                    numbers in one canonical form, written by this project (never
 *                    json_dumps), itself a valid spec that parses to the same job
 *   gb_job_id_input  canonical text + "\n" + core version: what the server hashes
 *                    (SHA-256) to get the job id
 *   gb_job_run       run the core and encode the result as JSON text
 *
 * Thread-safety: a gb_job is immutable after parsing and may be shared by threads.
 */
#ifndef GB_API_H
#define GB_API_H

#include <stddef.h>

#include "core/status.h"

/* An RFC 9457 problem. Fields are NUL-terminated, truncated to fit. */
typedef struct gb_problem {
	int status;          /* HTTP status: 400, 404, 409, 413, 422, 500, 503, ... */
	char type[64];       /* short slug: "invalid-json", "unknown-field", "invalid-type",
			      * "out-of-range", "invalid-physics", "unknown-kind",
			      * "job-failed", "cancelled", ... (the document's type is
			      * "https://gimbal.invalid/problems/<slug>") */
	char title[128];     /* one line for a human */
	char detail[512];    /* what is wrong, naming the value */
	char pointer[256];   /* JSON pointer of the field at fault ("/model/gamma"), "" if none */
} gb_problem;

/*
 * Fill p (when not NULL). printf-style detail. title NULL: the slug's fixed title
 * ("unknown-field" -> "Unknown field"). Every field is left valid UTF-8 (a multi-byte
 * character cut by truncation is dropped). Returns status.
 */
int gb_problem_set(gb_problem *p, int status, const char *type, const char *title,
		   const char *pointer, const char *fmt, ...)
	__attribute__((format(printf, 6, 7)));

/*
 * The problem as application/problem+json text (malloc'd, NUL-terminated; caller frees);
 * with "instance" when instance != NULL. NULL on allocation failure.
 */
char *gb_problem_json(const gb_problem *p, const char *instance);

typedef struct gb_job gb_job;

/*
 * Parse and validate a job spec from JSON text (need not be NUL-terminated). Returns the
 * job, or NULL with p filled: 400 for text that is not a JSON object (or has duplicate
 * keys), 422 for a well-formed object with a bad field (unknown field, wrong type,
 * non-finite or out-of-range value, invalid physics, unknown kind), always with the JSON
 * pointer of the field. Free with gb_job_free.
 */
gb_job *gb_job_parse(const char *text, size_t len, gb_problem *p);
void gb_job_free(gb_job *job);

/*
 * The result text of a finished job, by id: malloc'd (*len bytes), NULL when the store
 * has no finished job of that id. The caller of gb_job_parse_ex provides it.
 */
typedef char *(*gb_result_lookup_fn)(const char *id, size_t *len, void *ctx);

/*
 * gb_job_parse, resolving "from_job" (kind ihb): the earlier ihb job's coefficients (and
 * its q and winding, unless the spec gives them) become the spec's guess, so the
 * canonical text, and the id, hold the coefficients rather than the id. A missing or
 * unfinished job, or one without coefficients, is a 422 at /from_job; with lookup NULL
 * from_job is refused (422). Likewise "attractors": {"from_job": id} of a basin spec: the
 * earlier basin job's verified periodic attractors' points, inlined (422 at
 * /attractors/from_job when it has none).
 */
gb_job *gb_job_parse_ex(const char *text, size_t len, gb_result_lookup_fn lookup,
			void *ctx, gb_problem *p);

/* The kind ("simulate", ...). Borrowed, lives as long as job. */
const char *gb_job_kind(const gb_job *job);
/* Canonical text and its length (borrowed, lives as long as job). */
const char *gb_job_canonical(const gb_job *job);
size_t gb_job_canonical_len(const gb_job *job);
/* Canonical text + "\n" + gb_core_version(), malloc'd; caller frees. NULL on ENOMEM. */
char *gb_job_id_input(const gb_job *job);

/*
 * Run the job. On GB_OK *result is malloc'd JSON text (NUL-terminated, *len bytes) that
 * the caller frees: the result document with only finite numbers. On failure p holds
 * the reason (GB_ECANCELED: 409 "cancelled"; a failed computation: 422 "job-failed"
 * for an input the core rejects, 500 "job-failed" otherwise). progress may be NULL.
 */
gb_status gb_job_run(const gb_job *job, gb_progress_fn progress, void *ctx,
		     char **result, size_t *len, gb_problem *p);

/*
 * The work of a job as independent tasks plus a reduce step: the server runs the tasks
 * on any of its workers (a bifurcation sweep's parameter values spread over all cores)
 * and reduces when all are done; gb_job_run does the same in one thread. The result
 * text does not depend on which thread ran which task.
 *
 * gb_job_run_task: task i in [0, gb_job_ntasks) into *out (free with
 * gb_task_result_free), or a problem as gb_job_run. gb_job_reduce: the result text from
 * all tasks' results in task order (malloc'd, one final newline). Thread-safe for
 * distinct tasks of one job.
 */
typedef struct gb_task_result gb_task_result;
size_t gb_job_ntasks(const gb_job *job);
/* 1 when each task's progress is the whole job's fraction (the tasks of a crew that
 * share one computation: basin), 0 when it is the task's own (the job's is the mean). */
int gb_job_shared_progress(const gb_job *job);
gb_status gb_job_run_task(const gb_job *job, size_t i, gb_progress_fn progress, void *ctx,
			  gb_task_result **out, gb_problem *p);
void gb_task_result_free(gb_task_result *r);
gb_status gb_job_reduce(const gb_job *job, gb_task_result *const *results, char **result,
			size_t *len, gb_problem *p);

/*
 * What a running task reports besides its fraction, for the daemon's partial results
 * (GET /v1/jobs/{id}/partial) and the stage of its event stream. item: one finished value
 * of a sweep as a JSON object text (len bytes, no newline; borrowed for the call), with
 * its "index" in the spec's values. stage: the named stage the task is in ("sweep",
 * "transient", ...), and param (NULL: none) the parameter it is at ("gamma", or "period"
 * for the forcing period reached) with value. period: the forcing periods (tau / T)
 * reached in the integration in progress, where the kind integrates in time (a kind
 * whose fraction runs through several integrations, such as simulate's main run and its
 * error estimate, reports the one running; it restarts from 0 with each), or -1 for
 * none (a stage reported resets it to none). item and stage are called from the task's
 * thread as often as values finish or stages change, period at most as often as the
 * progress function (never from a hot loop). Any may be NULL.
 */
typedef struct gb_task_sink {
	void (*item)(const char *json, size_t len, void *ctx);
	void (*stage)(const char *stage, const char *param, double value, void *ctx);
	void *ctx;
	void (*period)(double period, void *ctx);
	/* unit: a unit of a kind with units of its own (gb_job_nunits: a basin job's slab of
	 * node images) finished inside a task, its bytes those of gb_job_run_unit(i), to be
	 * recorded and given back to gb_job_units_preload by a later attempt; or, with i >=
	 * gb_job_nunits, task k of settling round r of the job's staged reduce finished inside
	 * a task (i = GB_JOB_ROUND_KEY(nunits, r) + k), its bytes those of gb_job_stage_run
	 * (k) in round r (what `gimbal run --mpi` records under the same key), to be given
	 * back to gb_job_rounds_preload. May be NULL. */
	void (*unit)(size_t i, const unsigned char *bytes, size_t len, void *ctx);
	/*
	 * Checkpoints of a long task (checkpoint NULL: none), so that an attempt after a
	 * crash goes on where the last one was: checkpoint(bytes, len, ctx) keeps the task's
	 * state (bytes borrowed for the call; each replaces the one before), called at most
	 * every checkpoint_every_s seconds of the task (0: GB_CHECKPOINT_EVERY_S); resume
	 * (resume_len bytes; NULL: none) is the last state an earlier attempt of this task
	 * kept, from which the task goes on to the same result text (the cost block's wall
	 * times aside); bytes that do not fit the job are ignored (the task runs from its
	 * start). note(text, ctx) (may be NULL) is told, once, what a resume took over
	 * ("resumed from a checkpoint: ..."), or why a resume was not possible. Which tasks
	 * keep checkpoints: api/checkpoint.c.
	 */
	void (*checkpoint)(const void *bytes, size_t len, void *ctx);
	double checkpoint_every_s;
	const void *resume;
	size_t resume_len;
	void (*note)(const char *text, void *ctx);
} gb_task_sink;

/* The default seconds between two checkpoints of a task. */
#define GB_CHECKPOINT_EVERY_S 5.0

/* gb_job_run_task and gb_job_run_unit with a sink (NULL: none, as those). The results
 * are the same with or without one. */
gb_status gb_job_run_task_sink(const gb_job *job, size_t i, gb_progress_fn progress,
			       void *ctx, const gb_task_sink *sink, gb_task_result **out,
			       gb_problem *p);
gb_status gb_job_run_unit_sink(const gb_job *job, size_t i, gb_progress_fn progress,
			       void *ctx, const gb_task_sink *sink, unsigned char **bytes,
			       size_t *len, gb_problem *p);

/*
 * The work of a job as units that can run in other processes (`gimbal run --mpi`, the
 * restart records): unit i is task i of a kind whose task outputs have a byte form; a
 * basin job with node images has slabs of them as its units (its reduce then runs the
 * interpolated map, the settling, the check and the fractal measures); else the job is
 * one unit (gb_job_run: its bytes are the result text). gb_job_run_unit:
 * unit i's output as bytes (*bytes malloc'd, *len bytes; free()), or a problem as
 * gb_job_run. gb_job_reduce_units: the result text from the n units' bytes in unit order:
 * byte for byte gb_job_run's (the cost block aside: wall times are the units' own), for
 * bytes made by this build; bytes of another build, or corrupt ones, are a 500 problem.
 */
size_t gb_job_nunits(const gb_job *job);
/* 1 when unit i is task i (a kind whose task outputs have a byte form: the daemon's
 * workers run such a job's tasks as units and record them); 0 when the job is one unit
 * or its kind has units of its own (basin: the node images in slabs, then the rest of the
 * job in gb_job_reduce_units, on the process that reduces). */
int gb_job_units_are_tasks(const gb_job *job);
gb_status gb_job_run_unit(const gb_job *job, size_t i, gb_progress_fn progress, void *ctx,
			  unsigned char **bytes, size_t *len, gb_problem *p);
gb_status gb_job_reduce_units(const gb_job *job, const unsigned char *const *bytes,
			      const size_t *lens, char **result, size_t *len, gb_problem *p);
/*
 * The finished values in unit i's bytes (len of them, made by gb_job_run_unit), reported
 * to sink->item as the unit's run reports them (the same texts, in the same order): for
 * a unit that is not run now but was recorded by an earlier attempt or by a launched
 * run. GB_OK (nothing reported for a job whose units are not tasks, a kind without
 * partial values, or a sink without item); GB_EINVAL for bytes that are not unit i's of
 * this build (nothing reported); GB_ENOMEM.
 */
gb_status gb_job_unit_items(const gb_job *job, size_t i, const unsigned char *bytes,
			    size_t len, const gb_task_sink *sink);
/*
 * Units of a kind with units of its own recorded by an earlier attempt (from its sink's
 * unit callback, or gb_job_run_unit): bytes[i] (lens[i]) for unit i < gb_job_nunits, NULL
 * where none. The job's next run (its tasks, gb_job_run) loads them in place of
 * computing them (the bytes are copied; a unit whose bytes are not this build's is
 * computed after all). Returns the number kept; 0 for a job without such units or while
 * it runs.
 */
size_t gb_job_units_preload(const gb_job *job, const unsigned char *const *bytes,
			    const size_t *lens);

/*
 * The reduce of the units in stages (api/stage.c), for processes that share its rounds of
 * parallel tasks (`gimbal run --mpi`: a micm basin job's settling rounds over the ranks).
 * Each process holds the reduce's state in its parsed job (one staged reduce per job at a
 * time, not with gb_job_run of the same job). gb_job_staged: 1 when the job has them.
 * gb_job_stage_begin: from the gb_job_nunits units' bytes (as gb_job_reduce_units) to
 * the first round (the bytes are not kept). gb_job_stage_tasks: the current round's tasks
 * (0: the rounds are over). gb_job_stage_run: task k run here, applied to this state,
 * its output as bytes (*bytes malloc'd). gb_job_stage_load: task k's bytes (from
 * gb_job_stage_run of the same job in the same round, any process of this build) applied
 * in place of running it; loading a task that ran here changes nothing. Once every task
 * of the round ran or was loaded, gb_job_stage_reduce ends the round (the next one is
 * then listed), the same on every process that holds the same state. gb_job_stage_finish:
 * the result text, byte for byte gb_job_reduce_units's (the cost block aside), and the
 * state reset. gb_job_stage_abort: the state reset at any stage (harmless without one).
 * Every call but abort returns GB_OK or a problem (500 for bytes that are not the task's
 * or the units', GB_ENOMEM, GB_EINVAL out of order); after a failure, abort.
 */
int gb_job_staged(const gb_job *job);
/*
 * The record key of task k of settling round r (from 0) of a job of n units: the key
 * past the units under which a process that runs the rounds records the task's bytes
 * (`gimbal run --mpi`'s store rows, the daemon's task rows: the same rows), 2^20 keys a
 * round (a round has at most 1e8 / 512 tasks).
 */
#define GB_JOB_ROUND_KEY(n, r) ((size_t)(n) + ((size_t)(r) << 20))
/*
 * Settle tasks recorded by an earlier attempt of the job (under GB_JOB_ROUND_KEY, the
 * bytes of gb_job_stage_run or of the sink's unit callback; keys below gb_job_nunits are
 * skipped): n rows, in key order. The job's next run through its tasks (gb_job_run_task,
 * gb_job_run) loads each round's recorded tasks when that round begins and runs only
 * the others (a round's reduce needs all its tasks), the same state bit for bit; bytes
 * that are not the round's task (another build, another split of the round) are run
 * after all. Copied. Returns the rows kept; 0 for a job without a staged reduce or while
 * it runs.
 */
size_t gb_job_rounds_preload(const gb_job *job, size_t n, const size_t *keys,
			     const unsigned char *const *bytes, const size_t *lens);
gb_status gb_job_stage_begin(const gb_job *job, const unsigned char *const *bytes,
			     const size_t *lens, gb_problem *p);
size_t gb_job_stage_tasks(const gb_job *job);
gb_status gb_job_stage_run(const gb_job *job, size_t k, unsigned char **bytes, size_t *len,
			   gb_problem *p);
gb_status gb_job_stage_load(const gb_job *job, size_t k, const unsigned char *bytes,
			    size_t len, gb_problem *p);
gb_status gb_job_stage_reduce(const gb_job *job, gb_problem *p);
gb_status gb_job_stage_finish(const gb_job *job, char **result, size_t *len, gb_problem *p);
void gb_job_stage_abort(const gb_job *job);

/*
 * The served OpenAPI document (api/openapi.c): base (server/openapi.json: paths and the
 * non-spec schemas) with the spec schemas of every kind made from the field descriptions
 * of api/, and the examples ({"<kind>": {"summary", "spec", "result"}}, NULL: none).
 * *out is malloc'd indented JSON text with a final newline (*out_len bytes). Returns 0,
 * or -1 with p filled.
 */
int gb_openapi_document(const char *base, size_t base_len, const char *examples,
			size_t examples_len, char **out, size_t *out_len, gb_problem *p);

/*
 * The fields of a kind as a Markdown table (pointer, type, default, range, meaning),
 * made from its field descriptions; malloc'd, or NULL for an unknown kind or ENOMEM.
 */
char *gb_fields_markdown(const char *kind);

/* The kinds this build can run, NULL-terminated. */
extern const char *const gb_job_kinds[];

/*
 * Write a double in canonical form into buf (at least 32 bytes): the shortest decimal
 * that reads back as the same double ("%.{1..17}g"), "-0" written as "0", integers
 * without exponent or point up to 2^53. Returns the length; -1 (buf "" when size > 0)
 * when d is not finite or size < 32, so "inf" and "nan" are never written.
 */
int gb_canon_double(char *buf, size_t size, double d);

#endif
