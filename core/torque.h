/*
 * torque.h: open-loop control torques m(tau) on the beta axis (MODEL.md's m), the
 * constant, periodic and square-wave (dither) torques of the paper's sections 8-10.
 *
 * A torque is piecewise smooth: piece k covers [switch_k, switch_{k+1}); the integrator
 * stops on every switch time and evaluates the torque of the piece it is on, never of
 * the next one, so no step ever straddles a discontinuity. Switch times are computed as
 * t_on + k * half_period (never summed), so they stay exact over long horizons.
 *
 * Pure functions, thread-safe.
 */
#ifndef GB_TORQUE_H
#define GB_TORQUE_H

#include "core/model.h"
#include "core/status.h"

typedef enum gb_torque_kind {
	GB_TORQUE_NONE = 0,   /* m = 0 */
	GB_TORQUE_CONSTANT,   /* m = amplitude for tau >= t_on (section 8's gamma2) */
	GB_TORQUE_PERIODIC,   /* m = amplitude sin(omega tau + phase) for tau >= t_on
			       * (section 9; the phase is of absolute time tau, not of
			       * tau - t_on) */
	GB_TORQUE_SQUARE      /* m = +-amplitude, `frequency` cycles per tau unit, starting
			       * with + at t_on (section 10's dither) */
} gb_torque_kind;

typedef struct gb_torque {
	gb_torque_kind kind;  /* which law */
	double amplitude;     /* gamma2, in the units of MODEL.md's m */
	double omega;         /* angular frequency of the periodic torque */
	double phase;         /* phase of the periodic torque, radians (zeroed: 0) */
	double frequency;     /* square wave: cycles per tau unit (> 0) */
	double t_on;          /* the torque acts from this time on (0: from the start) */
} gb_torque;

/* Check the fields; err->field is "torque/<name>". */
gb_status gb_torque_check(const gb_torque *q, gb_error *err);

/*
 * The piece that contains tau (right-continuous): -1 before t_on (torque off), then
 * 0, 1, 2, ... (a single piece 0 for the smooth kinds).
 */
long gb_torque_piece(const gb_torque *q, double tau);

/* Start time of piece k + 1, the next switch after piece k; INFINITY when none. */
double gb_torque_switch_after(const gb_torque *q, long k);

/* m(tau) on piece k (tau should lie in piece k or on its closing boundary). */
double gb_torque_value(const gb_torque *q, long k, double tau);

/*
 * Taylor coefficients of m about tau on piece k, mq[j] = m^(j)(tau) / j!, j = 0..order
 * (the taylor method's series of the model takes them): a sin(omega tau + phase) by its
 * known derivatives, a constant piece as mq[0] alone.
 */
void gb_torque_series(const gb_torque *q, long k, double tau, int order, double *mq);

/*
 * Taylor coefficients of the model's solution through x at tau to order, with q's torque
 * on piece k (none when q->kind is GB_TORQUE_NONE): the series callback of the taylor
 * method in every run that takes a torque (simulate, section). 0, or -1 when order
 * exceeds GB_MODEL_SERIES_MAX_ORDER.
 */
int gb_torque_model_series(const gb_model *m, const gb_torque *q, long k, double tau,
			   const double *x, int order, double *coef);

#endif
