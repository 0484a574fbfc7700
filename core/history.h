/*
 * history.h: the recent past of a solution, for right-hand sides with delays
 * (x(tau - tau_d) in delayed-feedback and bang-bang control).
 *
 * After each accepted step the caller pushes the step: the history samples the
 * driver's dense output at 8 Chebyshev points of the step, which reproduces every dense
 * output of this project exactly (polynomials of degree <= 7: Hermite 3, dopri5 4,
 * dop853 7), and evaluates it later by barycentric interpolation. Before the start time
 * the initial function phi gives the state. Steps that ended more than `span` before
 * the start of the newest one are forgotten (a ring buffer that grows, by doubling, only when a step is shorter
 * than any before: the hot loop does not allocate once the step sizes have settled).
 *
 * A delayed RHS must only ask for times already pushed: with delay tau_d, give the
 * integrator hmax <= tau_d, so that t + h - tau_d <= t.
 *
 * Thread-safety: one history per integration; not shared.
 */
#ifndef GB_HISTORY_H
#define GB_HISTORY_H

#include <stddef.h>

#include "core/ode.h"
#include "core/status.h"

/* The initial function: the state at time t < t0. */
typedef void (*gb_history_fn)(double t, double *x, void *ctx);

typedef struct gb_history gb_history;

/*
 * A history of dimension dim keeping at least `span` time units (> 0), starting at t0
 * with the initial function phi (borrowed ctx). NULL on ENOMEM or bad arguments.
 */
gb_history *gb_history_new(size_t dim, double span, double t0, gb_history_fn phi,
			   void *ctx, gb_error *err);
void gb_history_free(gb_history *h);

/*
 * The ring's size cap: a run whose steps shrink without end (a relay that chatters)
 * would otherwise grow it until the machine's memory is gone (bang-bang with the rates
 * cancelled at gamma 3.069, K 0.05, delta 1e-3 reached 6.4 GB resident). The longest
 * span kept here is delayed feedback's with R = 0.9, 350 T: at the 845 steps a period
 * of the section 11 preset (two runs, tangent on: 236490 steps over 280 periods), some
 * 3e5 steps, a ring of 2^19 slots, 210 MB for a 6-dimensional state; a tighter rtol
 * takes more steps, so the cap leaves room for 4 times that.
 */
#define GB_HISTORY_BYTES_MAX (1024.0 * 1024 * 1024)

/*
 * Append the last accepted step of ode. GB_ENOMEM; GB_ESTEP when the steps kept would
 * take more than GB_HISTORY_BYTES_MAX (the steps are too short for the span: nothing
 * appended); or the dense output's failure.
 */
gb_status gb_history_push(gb_history *h, gb_ode *ode);

/*
 * x(t): phi for t < t0; the interpolant of the step containing t otherwise. Returns
 * GB_EINVAL when t is later than the newest step or older than what is kept.
 */
gb_status gb_history_eval(const gb_history *h, double t, double *x);

/*
 * The rate of component i at t: the derivative of the step's interpolant (the dense
 * output's, exactly; Schneider and Werner's formula for the barycentric form), on the
 * step that contains t (right-continuous at a step boundary, as gb_history_eval).
 * Returns GB_EINVAL as gb_history_eval, and also before t0 (phi has no rate here).
 */
gb_status gb_history_eval_rate(const gb_history *h, double t, size_t i, double *v);

/* Time up to which the history is known (t0 before any push). */
double gb_history_t_end(const gb_history *h);

/* Steps kept now (for the message of a GB_ESTEP). */
size_t gb_history_count(const gb_history *h);

#endif
