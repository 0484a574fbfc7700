/*
 * simulate.h: the simulate analysis. Integrate the model from `initial` over
 * [0, t_end], drop [0, transient), and return
 *   - the trajectory sampled at evenly spaced times over [transient, t_end] (at most
 *     max_points of them, by dense output: never the raw steps),
 *   - the stroboscopic section: the states at tau = n T in [transient, t_end]
 *     (steps land exactly on these times; beta is not wrapped),
 *   - the drift of the invariants that apply (p when k1 = 0; E when also k2 = gamma = 0
 *     and no torque),
 *   - accuracy (method, tolerances, steps, local error estimates, and a global error
 *     estimate from a companion run) and cost.
 *
 * Global error estimate: a companion run at a hundredth of the tolerances (fixed steps:
 * half the step, with Richardson's factor 1/(1 - 2^-p)), compared with the main run on
 * the section points. Two extents:
 *   GB_ESTIMATE_FULL    over the whole horizon: the error at every section point is
 *                       measured (the companion's own error is ~1/30 of it or less), and
 *                       the predictability horizon is the first section time where it
 *                       exceeds 0.1 rad (beyond it no pointwise error holds: chaos);
 *                       costs about 1.8x the main run with dop853,
 *   GB_ESTIMATE_PREFIX  over [0, t_p], t_p = max(4 T, t_end / 4) rounded to a section
 *                       time, extrapolated to t_end: linearly, or exponentially at the
 *                       measured rate when the running maximum of the error grew more
 *                       than 4-fold over the second half of the prefix. Cheap, but a
 *                       slowly chaotic orbit can hide its growth from a short prefix.
 *
 * Error-targeted mode (target_error > 0): the core picks the method and tolerances
 * (dop853, the fastest method of this build at every error from 1e-3 to 1e-12 in
 * `gimbal bench integrators`), starting from rtol = target / 10, measures the error with
 * GB_ESTIMATE_FULL and tightens the tolerances until it is at most the target (at most
 * 4 runs, down to rtol 1e-13), or stops when the run outlives twice its
 * predictability horizon (chaos), saying so (target_met = 0).
 *
 * Ownership: gb_simulate_run fills a caller-owned result; free its arrays with
 * gb_simulate_result_clear (safe on a zeroed or already cleared result).
 */
#ifndef GB_SIMULATE_H
#define GB_SIMULATE_H

#include <stddef.h>

#include "core/model.h"
#include "core/ode.h"
#include "core/status.h"
#include "core/torque.h"

typedef enum gb_estimate_kind {
	GB_ESTIMATE_NONE = 0,     /* local error estimates only */
	GB_ESTIMATE_PREFIX,       /* companion over a prefix, extrapolated */
	GB_ESTIMATE_FULL          /* companion over the whole horizon */
} gb_estimate_kind;

typedef struct gb_simulate_spec {
	gb_model model;                 /* parameters (checked by gb_simulate_run) */
	double initial[3];              /* (alpha_dot, beta, beta_dot) at tau = 0 */
	double t_end;                   /* end of the run, tau units, > 0 */
	double transient;               /* dropped before output, 0 <= transient < t_end */
	const gb_stepper_type *method;  /* integration method */
	gb_ode_opts ode;                /* tolerances (adaptive) or step h (fixed) */
	size_t max_points;              /* most trajectory samples returned, >= 2 */
	gb_torque torque;               /* open-loop control torque (zeroed: none) */
	double target_error;            /* > 0: error-targeted mode (method and ode ignored) */
	int estimate;                   /* a gb_estimate_kind (error-targeted mode: FULL) */
} gb_simulate_spec;

/*
 * The reported global error is GB_GLOBAL_MARGIN times the measured difference to the
 * companion, for the companion's own error: a hundredth of the tolerance gives dop853
 * 18 to 400 times less error in `gimbal bench integrators`; 1.25 covers a ratio of 4.
 */
#define GB_GLOBAL_MARGIN 1.25

typedef struct gb_global_error {
	int done;            /* a gb_estimate_kind: the estimate made (0: none) */
	double value;        /* estimated max error over the section points up to t_end,
			      * GB_GLOBAL_MARGIN included */
	double prefix;       /* measured max error over the section points in [0, t_p] */
	double t_prefix;     /* t_p (t_end for FULL) */
	int exponential;     /* PREFIX: the error grew exponentially over the prefix */
	double rate;         /* its growth rate per tau unit, when exponential */
	double horizon;      /* predictability horizon: FULL, the first section time with
			      * an error above 0.1; PREFIX, where the extrapolated error
			      * reaches 0.1; INFINITY when not reached */
	unsigned long nfe;   /* RHS evaluations of the companion run */
	double wall_s;       /* its wall time */
} gb_global_error;

typedef struct gb_invariant_drift {
	int applies;        /* 1 when the invariant is conserved by this model */
	double initial;     /* its value at tau = 0 */
	double max_abs;     /* max over accepted steps of |I(tau) - I(0)| */
	double max_rel;     /* max_abs / |I(0)| (or max_abs when I(0) = 0) */
} gb_invariant_drift;

typedef struct gb_simulate_result {
	size_t n;                 /* trajectory samples */
	double *t;                /* n times */
	double *x;                /* 3 n states, row-major */
	size_t n_section;         /* section points */
	double *section_t;        /* n_section times n T */
	double *section_x;        /* 3 n_section states */
	gb_invariant_drift p;     /* momentum of the cyclic angle */
	gb_invariant_drift E;     /* energy */
	gb_ode_stats stats;       /* steps, RHS evaluations, local error estimates */
	double h_used;            /* fixed-step methods: the largest step used (landing on stops) */
	unsigned long switches;   /* torque discontinuities stepped onto */
	const gb_stepper_type *method;  /* the method used (the picked one in error mode) */
	gb_ode_opts ode;          /* the tolerances or step used */
	int attempts;             /* error mode: main runs made (1 otherwise) */
	int target_met;           /* error mode: the estimate is at most the target */
	gb_global_error global;   /* the global error estimate (global.done = 0: none) */
	unsigned long nfe_total;  /* RHS evaluations of the whole call: every attempt and
				   * companion run */
	double wall_total;        /* wall time of the whole call, seconds */
	double wall_s;            /* wall time of the integration, seconds */
} gb_simulate_result;

/* Default and limits used by parsers. */
#define GB_SIMULATE_MAX_POINTS_DEFAULT 2000
#define GB_SIMULATE_MAX_POINTS_LIMIT 1000000

/*
 * Run. Returns GB_OK; GB_EINVAL with err->field for a bad spec (model physics, times,
 * options); GB_ECANCELED when progress asked to stop; GB_ESTEP or GB_ENONFINITE when the
 * integration failed; GB_ENOMEM. On failure the result holds nothing to free.
 */
gb_status gb_simulate_run(const gb_simulate_spec *spec, gb_progress_fn progress, void *ctx,
			  gb_simulate_result *res, gb_error *err);

void gb_simulate_result_clear(gb_simulate_result *res);

#endif
