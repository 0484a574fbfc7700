/*
 * simulate.h: the simulate analysis. Integrate the model from `initial` over
 * [0, t_end], drop [0, transient), and return
 *   - the trajectory sampled at evenly spaced times over [transient, t_end] (at most
 *     max_points of them, by dense output: never the raw steps),
 *   - the stroboscopic section: the states at tau = n T in [transient, t_end]
 *     (steps land exactly on these times; beta is not wrapped),
 *   - the drift of the invariants that apply (p when k1 = 0; E when also k2 = gamma = 0
 *     and no torque),
 *   - accuracy (method, tolerances, steps, local error estimates) and cost.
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

typedef struct gb_simulate_spec {
	gb_model model;                 /* parameters (checked by gb_simulate_run) */
	double initial[3];              /* (alpha_dot, beta, beta_dot) at tau = 0 */
	double t_end;                   /* end of the run, tau units, > 0 */
	double transient;               /* dropped before output, 0 <= transient < t_end */
	const gb_stepper_type *method;  /* integration method */
	gb_ode_opts ode;                /* tolerances (adaptive) or step h (fixed) */
	size_t max_points;              /* most trajectory samples returned, >= 2 */
	gb_torque torque;               /* open-loop control torque (zeroed: none) */
} gb_simulate_spec;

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
