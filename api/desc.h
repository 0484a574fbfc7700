/*
 * desc.h: each field of a job spec described once (private to api/).
 *
 * A kind's spec is a C struct; its fields are a table of gb_fdesc, one row per JSON
 * member: name, type, where it lives in the struct (offsetof), bounds, default (a
 * constant or a rule of the model's period), a one-line doc and the dashboard's form
 * hints. From the table come:
 *
 *   gb_desc_parse      validation with problems naming the field by JSON pointer
 *                      (unknown keys first, in document order; then the rows in table
 *                      order), defaults filled
 *   gb_desc_canonical  the canonical text: every member, defaults written, keys sorted
 *                      bytewise, numbers by gb_canon_double (so the job id)
 *   gb_desc_schema     the OpenAPI 3.0.3 schema of the object (components.schemas)
 *
 * Rules that tie fields together (transient < t_end, bounds in units of the period T,
 * the work of a job) stay as code: a row's `check` runs right after the row is read,
 * with everything above it in the table already filled.
 *
 * Offsets are from the start of the kind's spec struct at every level (a nested object
 * fills members of the same struct), so a check sees the whole spec.
 */
#ifndef GB_API_DESC_H
#define GB_API_DESC_H

#include <stddef.h>

#include <jansson.h>

#include "api/internal.h"

typedef enum gb_ftype {
	GB_F_NUMBER,    /* double */
	GB_F_INTEGER,   /* long; a JSON integer, or a real with an integral value */
	GB_F_BOOL,      /* int 0/1 */
	GB_F_ENUM,      /* int: index into names */
	GB_F_STATE,     /* double[3] (alpha_dot, beta, beta_dot), checked against the model */
	GB_F_OBJECT,    /* a nested object described by sub */
	GB_F_KIND,      /* "kind": checked by job.c; written as the kind's name */
	GB_F_CUSTOM     /* parse, canonical and schema by the hooks of custom */
} gb_ftype;

/* Flags of a row. */
enum {
	GB_FD_MIN = 1u << 0,        /* lo is a bound */
	GB_FD_MIN_OPEN = 1u << 1,   /* ... excluded: value > lo */
	GB_FD_MAX = 1u << 2,        /* hi is a bound */
	GB_FD_MAX_OPEN = 1u << 3,   /* ... excluded: value < hi */
	GB_FD_REQUIRED = 1u << 4,   /* absent: 422 missing-field */
	GB_FD_OPTIONAL = 1u << 5,   /* no default: absent leaves the member as it is (zero)
				     * and the canonical text leaves it out */
	GB_FD_NO_CANON = 1u << 6,   /* read, never written (folded into another member) */
	GB_FD_OMIT_DEFAULT = 1u << 7, /* written only when not the default (ids of older
				       * jobs, from before the field, stay) */
	GB_FD_ABSENT_EMPTY = 1u << 8, /* object: absent reads as {} and is always written
				       * (else absent: not present, not written) */
	GB_FD_AS_INT = 1u << 9,     /* GB_F_INTEGER: an int member (else long) */
	GB_FD_AS_SIZE = 1u << 10,   /* GB_F_INTEGER: a size_t member (else long) */
	GB_FD_CORE_BOUNDS = 1u << 11, /* the bounds are the core's check (gb_model_check):
				      * stated in the schema, enforced there, with its
				      * problem (tests/api check that the two agree) */
	GB_FD_TIME = 1u << 12       /* GB_F_NUMBER, a time in tau that may also be given in
				     * forcing periods, {"periods": n} = n T (the model's T);
				     * stored, bounded and written as tau, so both forms are
				     * one canonical spec and one job id */
};

/* What defaults and checks may read while a spec is parsed. */
typedef struct gb_fctx {
	const json_t *root;  /* the spec document */
	void *spec;          /* the kind's struct being filled */
	double T;            /* forcing period of the parsed model (0 before it) */
	const gb_model *model; /* the parsed model (NULL before it) */
	const gb_torque *torque; /* the parsed model's torque (NULL: the kind takes none) */
	double horizon;      /* integrator rows: the job's horizon (tau) */
	const char *horizon_ptr; /* ... and the field blamed for a too long run */
} gb_fctx;

typedef struct gb_fdesc gb_fdesc;

/* Hooks of a GB_F_CUSTOM row. */
typedef struct gb_fcustom {
	/* Read member f->name of obj (at pointer base; absent allowed) into c->spec. */
	int (*parse)(const json_t *obj, const char *base, const gb_fdesc *f, gb_fctx *c,
		     gb_problem *p);
	/* Append the member's value (without its key) to b; return 0 to leave the member
	 * out of the canonical text. */
	int (*canonical)(const gb_fdesc *f, const void *spec, gb_strbuf *b);
	/* The member's schema (a new reference), or a $ref; NULL on ENOMEM. */
	json_t *(*schema)(const gb_fdesc *f);
} gb_fcustom;

struct gb_fdesc {
	const char *name;           /* JSON member; NULL ends a table */
	gb_ftype type;
	size_t off;                 /* member of the kind's struct */
	unsigned flags;             /* GB_FD_* */
	double lo, hi;              /* bounds (GB_FD_MIN, GB_FD_MAX) */
	double dflt;                /* default: number, integer, bool (0/1), enum index */
	double (*dflt_rule)(const gb_fdesc *f, const gb_fctx *c); /* default rule (or NULL) */
	const char *dflt_doc;       /* the rule in words ("20 T"), for docs and forms */
	const double *dflt_state;   /* GB_F_STATE: its default */
	const char *const *names;   /* GB_F_ENUM: the values, NULL-terminated ... */
	size_t nnames;              /* ... or this many (when not 0) */
	const gb_fdesc *sub;        /* GB_F_OBJECT: its fields */
	size_t given_off;           /* int member set to 1 when given (0: none kept) */
	const gb_fcustom *custom;   /* GB_F_CUSTOM */
	const void *arg;            /* for custom hooks and checks */
	const char *schema_ref;     /* GB_F_OBJECT: components.schemas name (else inline) */
	/* Cross-field rule, run after the row is read (ptr: its pointer); 0 or problem. */
	int (*check)(gb_fctx *c, const gb_fdesc *f, const char *ptr, gb_problem *p);
	const char *doc;            /* one line */
	const char *form;           /* x-gimbal-form as JSON text, or NULL */
};

/* Member access. */
#define GB_FD_AT(spec, off, type) ((type *)((char *)(spec) + (off)))

/* Validate obj (at pointer base, "" for the root) into c->spec by the table f. */
int gb_desc_parse(const gb_fdesc *f, const json_t *obj, const char *base, gb_fctx *c,
		  gb_problem *p);
/* Append {...} of the table f: sorted keys, defaults written. */
void gb_desc_canonical(const gb_fdesc *f, const char *kind, const void *spec, gb_strbuf *b);
/* The object schema of table f (a new reference; NULL on ENOMEM). kind: the value of a
 * GB_F_KIND row (NULL if none). doc: the object's description (or NULL). */
json_t *gb_desc_schema(const gb_fdesc *f, const char *kind, const char *doc);
/* The schema of one row (its property schema); NULL on ENOMEM. */
json_t *gb_desc_field_schema(const gb_fdesc *f);

/* One number / integer read as a row would be (for custom hooks): absent -> the
 * default; bounds checked. */
int gb_desc_read(const gb_fdesc *f, const json_t *obj, const char *base, gb_fctx *c,
		 int *given, gb_problem *p);
/* A value for row f read elsewhere (a scan's end) within f's bounds: 0, or 422
 * out-of-range at ptr naming the bounds. */
int gb_desc_check_bounds(const gb_fdesc *f, double d, const char *ptr, gb_problem *p);
/* The row's default value as a double (dflt or dflt_rule). */
double gb_desc_default(const gb_fdesc *f, const gb_fctx *c);

/* ---- shared rows (spec_common.c, integrator.c, sweep.c) ----------------------------- */

extern const gb_fcustom gb_fc_model;       /* "model": off -> gb_model; sets c->T;
					    * arg: a gb_model_arg (NULL: no torque) */
extern const gb_fcustom gb_fc_integrator;  /* off -> gb_integrator; arg -> rules */
extern const gb_fcustom gb_fc_values;      /* sweep "values": off -> gb_sweep */
extern const gb_fdesc gb_model_rows[];     /* the fields of "model" (gb_model offsets),
					    * its torque apart (gb_model_arg) */

/*
 * The model row's arg: where the kind keeps model.torque (parsed once, with the model,
 * in spec_common.c) as a gb_torque of its spec struct. A kind whose model row has no
 * arg takes no torque: a given model.torque is refused (422 invalid-combination at
 * /model/torque, naming the kind). Absent torque: kind GB_TORQUE_NONE, nothing written
 * in the canonical text (the ids of specs from before torques stay).
 */
typedef struct gb_model_arg {
	size_t torque_off;     /* offset of the gb_torque in the kind's struct */
} gb_model_arg;

/*
 * The rows of a sweep over one model (or torque) parameter, in a kind's struct T at member M (a
 * gb_sweep): parameter (default gamma), mode, from, to (defaults for gamma only: other
 * parameters need from and to, or values), count, values. The canonical text lists the
 * values, so that from/to/count and the same explicit list are one job.
 */
#define GB_SWEEP_ROWS(T, M, mode_dflt, from_dflt, to_dflt, count_dflt) \
	{ .name = "parameter", .type = GB_F_ENUM, .off = offsetof(T, M.parameter), \
	  .names = gb_sweep_parameter_names, .nnames = GB_SWEEP_NPARAMS, .dflt = 8, \
	  .doc = "The model field swept, or a parameter of model.torque: torque.value " \
	  "(a constant torque), torque.amplitude (periodic or square), torque.omega " \
	  "(periodic).", .form = "{\"group\":\"Sweep\"}" }, \
	{ .name = "mode", .type = GB_F_ENUM, .off = offsetof(T, M.mode), \
	  .names = gb_sweep_modes, .dflt = (mode_dflt), .doc = "follow: each value starts " \
	  "from the last state of the previous one (one attractor's branch); fixed: each " \
	  "value starts from the same initial state (values run in parallel).", \
	  .form = "{\"group\":\"Sweep\"}" }, \
	{ .name = "from", .type = GB_F_NUMBER, .off = offsetof(T, M.from), \
	  .flags = GB_FD_NO_CANON, .dflt = (from_dflt), .given_off = offsetof(T, M.has_from), \
	  .doc = "First value (the default is gamma's; other parameters need from and to). " \
	  "Not with values.", .form = "{\"group\":\"Sweep\"}" }, \
	{ .name = "to", .type = GB_F_NUMBER, .off = offsetof(T, M.to), \
	  .flags = GB_FD_NO_CANON, .dflt = (to_dflt), .given_off = offsetof(T, M.has_to), \
	  .doc = "Last value, included. Not with values.", .form = "{\"group\":\"Sweep\"}" }, \
	{ .name = "count", .type = GB_F_INTEGER, .off = offsetof(T, M.count_in), \
	  .flags = GB_FD_NO_CANON | GB_FD_MIN | GB_FD_MAX, .lo = 1, .hi = GB_SWEEP_COUNT_MAX, \
	  .dflt = (count_dflt), .doc = "Evenly spaced values from from to to (1 needs " \
	  "from = to). Not with values.", .form = "{\"group\":\"Sweep\"}" }, \
	{ .name = "values", .type = GB_F_CUSTOM, .off = offsetof(T, M), \
	  .custom = &gb_fc_values, .doc = "The values, listed (instead of from, to, count)." }

/* The kinds' descriptions. */
extern const gb_fdesc gb_simulate_rows[], gb_bifurcation_rows[], gb_lyapunov_rows[],
	gb_stability_rows[], gb_ihb_rows[], gb_basin_rows[], gb_control_rows[];

/* Append the schemas of the shared parts (Model, State, integrators) to schemas. */
int gb_desc_shared_schemas(json_t *schemas);

#endif
