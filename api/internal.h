/*
 * internal.h: private helpers of the api layer (not for the server). Three groups:
 *
 *   gb_strbuf   a growable, capped text buffer for the canonical form
 *   gb_field_*  reading one field of a spec object with its JSON pointer, so that every
 *               validation error names the field (RFC 6901 pointer, ~ and / escaped)
 *   gb_enc_*    building the result document with Jansson, where a non-finite value is
 *               an error naming its place, never a silently dropped element
 *
 * and the per-kind entry points that job.c dispatches to. Functions here trust their
 * arguments (they are checked once, at the public boundary in api.h).
 */
#ifndef GB_API_INTERNAL_H
#define GB_API_INTERNAL_H

#include <stddef.h>

#include <jansson.h>

#include "api/api.h"
#include "core/simulate.h"

/* ---- gb_strbuf ------------------------------------------------------------------- */

/* Largest text a gb_strbuf holds: a canonical spec is well under a kilobyte. */
#define GB_STRBUF_CAP 65536

typedef struct gb_strbuf {
	char *s;       /* NUL-terminated text (malloc'd), NULL until the first append */
	size_t len;    /* bytes of text, without the NUL */
	size_t cap;    /* bytes allocated for s */
	int failed;    /* 1 after an allocation failure or the cap was hit: text is void */
} gb_strbuf;

void gb_strbuf_init(gb_strbuf *b);
void gb_strbuf_clear(gb_strbuf *b);
/* Append; on failure sets b->failed and later appends do nothing. */
void gb_strbuf_add(gb_strbuf *b, const char *s);
/* Append the canonical form of a finite double (gb_canon_double). */
void gb_strbuf_add_double(gb_strbuf *b, double d);
/* Take the text (caller frees), or NULL when b failed; b is cleared either way. */
char *gb_strbuf_take(gb_strbuf *b, size_t *len);

/* ---- problems -------------------------------------------------------------------- */

/* The fixed title of a slug ("unknown-field" -> "Unknown field"); never NULL. */
const char *gb_problem_title(const char *type);

/*
 * Make a valid UTF-8 string of s in place: truncation by snprintf may cut a multi-byte
 * sequence, and Jansson refuses to encode invalid UTF-8 (the problem document would then
 * be lost). Invalid bytes become '?'; an incomplete sequence at the end is dropped.
 */
void gb_utf8_repair(char *s);

/* ---- gb_field: reading spec fields with their JSON pointers ---------------------- */

/*
 * Append "/" + key, escaped per RFC 6901 (~ -> ~0, / -> ~1), to the pointer base, into
 * out (out_size bytes; truncated to fit). out may not alias base.
 */
void gb_pointer_join(char *out, size_t out_size, const char *base, const char *key);
/* The same for an array index. */
void gb_pointer_index(char *out, size_t out_size, const char *base, size_t i);

/* The JSON type of v in words ("a string", "an array", ...), for messages. */
const char *gb_json_type_name(const json_t *v);

/*
 * 422 "unknown-field" for the first key of obj (in document order) that is not in the
 * NULL-terminated list known; base is obj's pointer. Returns 0 when every key is known.
 */
int gb_field_check_keys(const json_t *obj, const char *base, const char *const known[],
			gb_problem *p);

/*
 * A finite JSON number (integer or real) at ptr: 0 and *out set, or 422 "invalid-type"
 * (not a number) / "out-of-range" (not finite) with p filled.
 */
int gb_field_number(const json_t *v, const char *ptr, double *out, gb_problem *p);


/* ---- gb_enc: result encoding with Jansson ---------------------------------------- */

/*
 * Each helper adds to a container; on failure it fills p (500 "job-failed") and returns
 * the status: GB_ENONFINITE for a non-finite value, with the detail "non-finite value at
 * <pointer>" naming the value's place in the result document, or GB_ENOMEM. base is the
 * JSON pointer of the container (obj), or of the array made (gb_enc_reals, gb_enc_rows3).
 */
gb_status gb_enc_set_real(json_t *obj, const char *base, const char *key, double v,
			  gb_problem *p);
/* obj[key] = v, taking the reference to v (which may be NULL: allocation failure). */
gb_status gb_enc_set_new(json_t *obj, const char *base, const char *key, json_t *v,
			 gb_problem *p);
/* A JSON array of the n values v[0..n-1]. */
gb_status gb_enc_reals(const double *v, size_t n, const char *base, json_t **out,
		       gb_problem *p);
/* A JSON array of n arrays of 3 values (v row-major, 3 n values). */
gb_status gb_enc_rows3(const double *v, size_t n, const char *base, json_t **out,
		       gb_problem *p);
/*
 * Dump doc as compact JSON with 17 significant digits (deterministic for a given Jansson
 * build) followed by exactly one "\n"; *text is malloc'd, *len its length.
 */
gb_status gb_enc_dump(const json_t *doc, char **text, size_t *len, gb_problem *p);
/* obj[key] = the n reals of v (finite, else a problem naming the element; the array's
 * pointer is base/key). */
gb_status gb_enc_set_reals(json_t *obj, const char *base, const char *key, const double *v,
			   size_t n, gb_problem *p);

/* ---- gb_enc_text: result text written directly (encode_text.c) ------------------- */

/*
 * The big arrays of a result (10^6 points) are written straight into the text, never as
 * a tree; small parts are trees dumped into the same text. The text is byte-identical to
 * gb_enc_dump of the whole tree (same flags; every real formatted by Jansson). Each
 * function appends, or fills p (500 "job-failed": GB_ENONFINITE naming the value's
 * pointer, as gb_enc_*, or GB_ENOMEM) and leaves w failed: later calls do nothing and
 * fail. Commas and braces between members are the caller's.
 */
#define GB_ENC_TEXT_CAP ((size_t)1 << 31)  /* largest text: 2 GiB */

typedef struct gb_enc_text {
	char *s;          /* the text so far, NUL-terminated (malloc'd), NULL until written */
	size_t len;       /* its bytes, without the NUL */
	size_t cap;       /* bytes allocated for s */
	int failed;       /* 1 after a failure: the text is void */
	json_t *real;     /* one real reused to format every number (NULL until the first) */
} gb_enc_text;

void gb_enc_text_init(gb_enc_text *w);
/* Free the text and the scratch real; NULL is a no-op. w may be reused after init. */
void gb_enc_text_clear(gb_enc_text *w);
/* Make room for n more bytes at once (an upper bound of the text: only the bytes written
 * become resident; gb_enc_text_take gives the rest back). */
gb_status gb_enc_text_reserve(gb_enc_text *w, size_t n, gb_problem *p);
/* n bytes of s, as they are. */
gb_status gb_enc_text_raw(gb_enc_text *w, const char *s, size_t n, gb_problem *p);
/* The NUL-terminated s, as it is. */
gb_status gb_enc_text_add(gb_enc_text *w, const char *s, gb_problem *p);
/* "key": (key a plain identifier: no character that JSON escapes). */
gb_status gb_enc_text_key(gb_enc_text *w, const char *key, gb_problem *p);
/* [v0,v1,...] of n finite reals; base is the array's pointer (problems name base/i). */
gb_status gb_enc_text_reals(gb_enc_text *w, const double *v, size_t n, const char *base,
			    gb_problem *p);
/* [[a,b,c],...] of n rows of 3 (v row-major); problems name base/i/k. */
gb_status gb_enc_text_rows3(gb_enc_text *w, const double *v, size_t n, const char *base,
			    gb_problem *p);
/* What of an object gb_enc_text_json writes: all of it, all but its closing brace (to
 * splice members after it), all but its opening brace (members spliced before it). */
enum { GB_ENC_WHOLE, GB_ENC_OPEN, GB_ENC_REST };
/* The dump of v (part: for an object, one of the above; anything else is whole). */
gb_status gb_enc_text_json(gb_enc_text *w, const json_t *v, int part, gb_problem *p);
/* The text with one final "\n" into *text (malloc'd, NUL-terminated, *len bytes);
 * w is cleared either way. */
gb_status gb_enc_text_take(gb_enc_text *w, char **text, size_t *len, gb_problem *p);

/* ---- shared parts of specs (spec_common.c, integrator.c) -------------------------- */

/* root[key] when an object, else a new empty object in *empty (the caller decrefs it):
 * absent reads as {}, one path for defaults and values; 422 invalid-type at /key when
 * not an object. */
int gb_spec_object_or_empty(const json_t *root, const char *key, const json_t **out,
			    json_t **empty, gb_problem *p);
/* root[key] when an object or absent (*out NULL); 422 invalid-type at base/key otherwise. */
int gb_spec_object(const json_t *root, const char *base, const char *key,
		   const json_t **out, gb_problem *p);

/*
 * The work of a square model.torque (q; other kinds pass): its switches, each a stop of
 * the integrator, over runs runs of horizon tau units each (from tau = 0; the torque
 * switches from its t_on on), at most GB_TORQUE_STOPS_MAX; 0, or a 422 at
 * /model/torque/frequency naming what to change (what: the job's runs, in words).
 */
#define GB_TORQUE_STOPS_MAX 2e7
int gb_torque_check_work(const gb_torque *q, double horizon, double runs, const char *what,
			 gb_problem *p);

struct gb_fctx;

/* What a kind accepts in "integrator", and its default. */
typedef struct gb_integrator_rules {
	int allow_error;                       /* {"error": E} accepted (and the default) */
	double default_error;                  /* its default */
	const gb_stepper_type *default_method; /* when !allow_error and no method field */
	double default_rtol;                   /* its rtol (atol = rtol / 100) */
	int estimate;                          /* the "estimate" field exists */
	/* The job's horizon (tau) from the spec read so far: bounds h and hmax. */
	double (*horizon)(const struct gb_fctx *c);
	const char *horizon_ptr;               /* the field blamed for a too long run */
} gb_integrator_rules;

/* The parsed "integrator". */
typedef struct gb_integrator {
	const gb_stepper_type *method;  /* method (error mode: dop853, the core's start) */
	int method_ix;                  /* its index in its family's names */
	gb_ode_opts ode;                /* tolerances or step */
	double target_error;            /* > 0: error-targeted */
	int estimate;                   /* a gb_estimate_kind */
	int has_hmax;                   /* the spec set hmax */
} gb_integrator;

extern const char *const gb_estimate_names[];
/* The methods of each family, NULL-terminated. */
extern const char *const gb_adaptive_names[];
extern const char *const gb_fixed_names[];

/* accuracy fields of the method: method, rtol, atol, tolerance (or h, tolerance null). */
gb_status gb_integrator_encode(json_t *acc, const char *base, const gb_integrator *in,
			       gb_problem *p);
/* The integrator schemas of every family into schemas; 0 or -1. */
int gb_integrator_schemas(json_t *schemas);

/* A sweep over a model parameter (sweep.c; its rows: GB_SWEEP_ROWS in desc.h). */
#define GB_SWEEP_COUNT_MAX 2001
typedef struct gb_sweep {
	int parameter;     /* index of the model field swept */
	int mode;          /* 0 follow, 1 fixed (gb_sweep_modes) */
	double from, to;   /* the ends, without values */
	long count_in;     /* the count, without values */
	int has_from, has_to; /* ends given */
	size_t count;      /* values */
	double *values;    /* malloc'd (gb_sweep_clear) */
	int follow;        /* 1: follow mode, 0: fixed */
	int listed;        /* the spec gave "values" (for pointers in messages) */
} gb_sweep;

extern const char *const gb_sweep_modes[];
void gb_sweep_clear(gb_sweep *sw);

/*
 * The parameters a sweep may take: the model's fields (gb_model_field_names, indices
 * 0 .. GB_MODEL_NFIELDS - 1), then the torque's "torque.value" (a constant torque),
 * "torque.amplitude" (periodic or square) and "torque.omega" (periodic), which need that
 * type in model.torque.
 */
#define GB_SWEEP_TORQUE_VALUE GB_MODEL_NFIELDS
#define GB_SWEEP_TORQUE_AMPLITUDE (GB_MODEL_NFIELDS + 1)
#define GB_SWEEP_TORQUE_OMEGA (GB_MODEL_NFIELDS + 2)
#define GB_SWEEP_NPARAMS (GB_MODEL_NFIELDS + 3)
extern const char *const gb_sweep_parameter_names[GB_SWEEP_NPARAMS + 1];
/* Value v of parameter (a gb_sweep's) into the model or the torque. */
void gb_sweep_apply(int parameter, double v, gb_model *m, gb_torque *q);

/* ---- the OpenAPI schemas of specs (openapi.c, desc.c) ----------------------------- */

/* Put the spec schemas of every kind (and the shared ones) into schemas; 0 or -1. */
int gb_openapi_spec_schemas(json_t *schemas, gb_problem *p);

/* ---- gb_wire: task outputs as bytes (wire.c) --------------------------------------- */

typedef struct gb_wire {
	unsigned char *s;   /* the bytes (malloc'd), NULL until the first put */
	size_t len, cap;
	int failed;         /* 1 after an allocation failure: the bytes are void */
} gb_wire;

typedef struct gb_wire_rd {
	const unsigned char *s;
	size_t len, at;     /* bytes, and where the next read starts */
	int failed;         /* 1 after a read past the end */
} gb_wire_rd;

void gb_wire_init(gb_wire *w);
void gb_wire_clear(gb_wire *w);
/* Append n bytes of p; on failure sets w->failed and later puts do nothing. */
void gb_wire_put(gb_wire *w, const void *p, size_t n);
/* Read n bytes into p: 0, or -1 (and r->failed) past the end. */
int gb_wire_get(gb_wire_rd *r, void *p, size_t n);
/* 1 when count items of size bytes are left to read (a count read from the bytes is
 * checked with it before allocating). */
int gb_wire_has(const gb_wire_rd *r, size_t count, size_t size);

/* ---- kinds ----------------------------------------------------------------------- */

/*
 * A job kind: how its spec is parsed and written canonically, and its work as ntasks
 * independent tasks plus a reduce step (ARCHITECTURE.md: a sweep over 601 parameter
 * values is 601 tasks). The server runs the tasks on any of its workers and reduces in
 * the worker that finishes last; gb_job_run runs them in order in the calling thread.
 * Task results must not depend on which thread ran them or in which order, so that the
 * result text is the same either way.
 */
struct gb_fdesc;

typedef struct gb_kind {
	const char *name;       /* "simulate", ... */
	const char *doc;        /* what a job of the kind computes (the schema's description) */
	const struct gb_fdesc *fields; /* its spec's description (desc.h) */
	size_t spec_size;       /* bytes of the kind's parsed spec (zeroed before parse) */
	/* Validate root into spec, defaults filled; 0, or p filled. */
	int (*parse)(const json_t *root, void *spec, gb_problem *p);
	/* Free what parse allocated inside spec (NULL: nothing). */
	void (*clear)(void *spec);
	/* The number of tasks (NULL: one). */
	size_t (*ntasks)(const void *spec);
	/* Task i: its partial result into *out (malloc'd, freed with free_task). */
	gb_status (*run_task)(const void *spec, size_t i, gb_progress_fn progress, void *ctx,
			      void **out, gb_problem *p);
	void (*free_task)(void *out);
	/* The result text (with one final newline) from the n partial results in order. */
	gb_status (*reduce)(const void *spec, void *const *outs, size_t n, char **result,
			    size_t *len, gb_problem *p);
	/* A task output as bytes and back (wire.c; NULL: the job is one unit, its result
	 * text). task_size: sizeof the output struct, checked by the unit's header. decode
	 * reads task i's output from r (counts checked against the bytes and the spec):
	 * GB_OK, GB_EINVAL for bytes that are not such an output, GB_ENOMEM. */
	size_t task_size;
	gb_status (*encode_task)(const void *spec, const void *out, struct gb_wire *w);
	gb_status (*decode_task)(const void *spec, size_t i, struct gb_wire_rd *r, void **out);
	int shared_progress;    /* 1: each task reports the job's fraction (a crew) */
	/* Optional (NULL: a kind without partial values): the items of task i's finished
	 * output (one decoded from its bytes), reported through the pair as run_task
	 * reports them (gb_report_item): the same texts, for a unit not run now (recorded
	 * by an earlier attempt, or run by a launched process). */
	void (*report_task)(const void *spec, size_t i, const void *out,
			    gb_progress_fn progress, void *ctx);
	/* Units that are not the tasks (wire.c; nunits NULL: none): a kind whose tasks share
	 * one computation in memory (basin's crew) but whose heavy stage splits into pieces
	 * that can run in other processes (the node images in slabs). nunits: how many (0:
	 * the job is one unit, as without). run_unit writes unit i's output to w (after
	 * wire.c's header, unit_size its tag). reduce_units: the result text from the n
	 * units' outputs (r[i] just past the header; counts checked against the spec,
	 * GB_EINVAL for bytes that are not such an output), doing the rest of the job there,
	 * byte for byte gb_job_run's but the cost block; ntasks is gb_job_ntasks. */
	size_t unit_size;
	size_t (*nunits)(const void *spec);
	gb_status (*run_unit)(const void *spec, size_t i, gb_progress_fn progress, void *ctx,
			      struct gb_wire *w, gb_problem *p);
	gb_status (*reduce_units)(const void *spec, size_t ntasks, struct gb_wire_rd *r,
				  size_t n, char **result, size_t *len, gb_problem *p);
	/* The reduce of the units in stages (api.h gb_job_stage_*; stage_begin NULL: none):
	 * a kind whose reduce has rounds of parallel tasks (basin: the settling), each
	 * process holding the reduce's state in the parsed spec. stage_begin: from the n
	 * units (r[i] past the header, as reduce_units) to the first round; stage_tasks: the
	 * current round's tasks (0: none left); stage_run: task k into w, applied here too;
	 * stage_load: task k's bytes (from stage_run elsewhere) applied; stage_reduce: the
	 * round's reduce, then the next round; stage_finish: the result text (ntasks as in
	 * reduce_units), the state reset; stage_abort: the state reset at any stage. */
	gb_status (*stage_begin)(const void *spec, struct gb_wire_rd *r, size_t n,
				 gb_problem *p);
	size_t (*stage_tasks)(const void *spec);
	gb_status (*stage_run)(const void *spec, size_t k, struct gb_wire *w, gb_problem *p);
	gb_status (*stage_load)(const void *spec, size_t k, const unsigned char *bytes,
				size_t len, gb_problem *p);
	gb_status (*stage_reduce)(const void *spec, gb_problem *p);
	gb_status (*stage_finish)(const void *spec, size_t ntasks, char **result, size_t *len,
				  gb_problem *p);
	void (*stage_abort)(const void *spec);
	/* Units recorded by an earlier attempt for the next run (api.h
	 * gb_job_units_preload; r[i].s NULL where none, else past the header): the count
	 * kept. NULL: none are taken. */
	size_t (*preload_units)(const void *spec, struct gb_wire_rd *r, size_t n);
	/* Settle tasks of its staged reduce's rounds recorded by an earlier attempt, for
	 * the next run (api.h gb_job_rounds_preload: n rows, keys GB_JOB_ROUND_KEY order):
	 * the count kept. NULL: none are taken. */
	size_t (*preload_rounds)(const void *spec, size_t n, const size_t *keys,
				 const unsigned char *const *bytes, const size_t *lens);
} gb_kind;

/* A job's kind and spec, a task result's data, and a decoded output as a task result
 * (job.c; *out NULL and out freed on failure). */
const gb_kind *gb_job_kind_of(const gb_job *job);
const void *gb_job_spec_of(const gb_job *job);
void *gb_task_result_data(gb_task_result *r);
gb_status gb_task_result_wrap(const gb_job *job, void *data, gb_task_result **out);

/*
 * A kind's task reporting to the sink of gb_job_run_task_sink, through the progress pair
 * it was given (progress, ctx): job.c passes its own progress function when there is a
 * sink, and these find the sink by it; with any other pair they do nothing, so a kind
 * calls them unconditionally (once a value, not in a hot loop). gb_report_item dumps item
 * (compact, 17 digits; a non-finite number drops the item); neither takes item's reference.
 */
void gb_report_item(gb_progress_fn progress, void *ctx, const json_t *item);
void gb_report_stage(gb_progress_fn progress, void *ctx, const char *stage,
		     const char *param, double value);
/* The forcing periods reached in the integration in progress (api.h; -1: none). */
void gb_report_period(gb_progress_fn progress, void *ctx, double period);
/* A core stage callback (gb_simulate_spec.stage's shape) that reports to the task's pair
 * to: the stage (no parameter), then the period. */
typedef struct gb_report_to {
	gb_progress_fn progress;    /* the task's progress pair, as given to it */
	void *ctx;
} gb_report_to;
void gb_report_core_stage(const char *stage, double period, void *to);
/* The kind's report_task of task i's output out through sink (job.c; nothing when the
 * kind has none or sink is NULL). */
void gb_job_report_task(const gb_job *job, size_t i, const void *out,
			const gb_task_sink *sink);
/* Unit i of a kind with units of its own finished inside a task: payload (what its
 * run_unit writes) with the unit header to the sink's unit callback (job.c). */
void gb_report_unit(gb_progress_fn progress, void *ctx, size_t i, const void *payload,
		    size_t len);
/* Task k of settling round r of a job with a staged reduce finished inside a task (run
 * there as gb_job_stage_run would run it): its bytes (those of gb_job_stage_run, no
 * header) to the sink's unit callback under GB_JOB_ROUND_KEY(nunits, r) + k (job.c).
 * gb_report_wants_rows: 1 when there is such a callback (so the bytes are worth making). */
void gb_report_row(gb_progress_fn progress, void *ctx, size_t key, const void *bytes,
		   size_t len);
int gb_report_wants_rows(gb_progress_fn progress, void *ctx);
/* The unit header of kind k into w (wire.c). */
void gb_wire_own_head(const gb_kind *k, gb_wire *w);
/* The checkpoints of the sink (api.h, gb_task_sink), found as gb_report_item finds it:
 * the seconds between two (0: the sink keeps none), keep one, the state to resume from
 * (NULL: none; *len its bytes), and a note for the log (printf-style). */
double gb_report_ckpt_every(gb_progress_fn progress, void *ctx);
void gb_report_checkpoint(gb_progress_fn progress, void *ctx, const void *bytes, size_t len);
const void *gb_report_resume(gb_progress_fn progress, void *ctx, size_t *len);
void gb_report_note(gb_progress_fn progress, void *ctx, const char *fmt, ...)
	__attribute__((format(printf, 3, 4)));
/* gb_job_run with a sink (the one unit of a kind without a byte form). */
gb_status gb_job_run_sink(const gb_job *job, gb_progress_fn progress, void *ctx,
			  const gb_task_sink *sink, char **result, size_t *len, gb_problem *p);

/* The n units' bytes of a kind with units of its own, checked (header) and opened past
 * it into *r (calloc'd; free()); GB_EINVAL with p for bytes of another build (wire.c). */
gb_status gb_wire_units_open(const gb_job *job, size_t n, const unsigned char *const *bytes,
			     const size_t *lens, gb_wire_rd **r, gb_problem *p);

/* The kinds of this build (kinds.c), NULL-terminated, in gb_job_kinds order. */
extern const gb_kind *const gb_kind_table[];

/* A failed core call as a problem: 409 cancelled, 422 a rejected input (with the
 * pointer of err->field), else 500. Returns s. */
gb_status gb_core_failed(gb_status s, const gb_error *err, gb_problem *p);

/* A parsed simulate job: the core spec plus what the canonical form needs to know. */
typedef struct gb_simulate_job {
	gb_simulate_spec spec;  /* as passed to gb_simulate_run, defaults filled */
	double period;          /* forcing period T of spec.model */
	gb_integrator integ;    /* the parsed integrator (copied into spec) */
	int has_spectrum;       /* output.spectrum given */
} gb_simulate_job;

/* Validate a simulate spec (kind already checked) into sj; 0, or p filled. */
int gb_simulate_job_parse(const json_t *root, gb_simulate_job *sj, gb_problem *p);
/* The result document of res (a successful run of sj) into *doc (caller decrefs). */
gb_status gb_simulate_result_encode(const gb_simulate_job *sj, const gb_simulate_result *res,
				    json_t **doc, gb_problem *p);
/*
 * The same document as text: gb_enc_dump of gb_simulate_result_encode's tree, byte for
 * byte, with the arrays written directly (a tree would cost about 100 bytes a number).
 * *text malloc'd (*len bytes, one final newline), or NULL with p filled as there.
 */
gb_status gb_simulate_result_text(const gb_simulate_job *sj, const gb_simulate_result *res,
				  char **text, size_t *len, gb_problem *p);
extern const gb_kind gb_kind_simulate;
extern const gb_kind gb_kind_bifurcation;
/* The bifurcation reduce through one Jansson tree: the reference that the kind's reduce
 * (the points written directly, byte-identical) is tested against. */
gb_status gb_bif_reduce_tree(const void *spec, void *const *outs, size_t n, char **result,
			     size_t *len, gb_problem *p);
extern const gb_kind gb_kind_lyapunov;
extern const gb_kind gb_kind_stability;
extern const gb_kind gb_kind_ihb;
extern const gb_kind gb_kind_basin;
extern const gb_kind gb_kind_control;

#endif
