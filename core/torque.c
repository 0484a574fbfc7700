/* torque.c: open-loop torques and their switch times (see torque.h). */
#include "core/torque.h"

#include <math.h>
#include <stddef.h>

gb_status gb_torque_check(const gb_torque *q, gb_error *err)
{
	if (q->kind == GB_TORQUE_NONE)
		return GB_OK;
	if (!isfinite(q->amplitude))
		return gb_error_set(err, GB_EINVAL, "torque/amplitude", "amplitude must be finite");
	if (!(q->t_on >= 0) || !isfinite(q->t_on))
		return gb_error_set(err, GB_EINVAL, "torque/t_on", "t_on must be >= 0 and finite");
	if (q->kind == GB_TORQUE_PERIODIC && !isfinite(q->omega))
		return gb_error_set(err, GB_EINVAL, "torque/omega", "omega must be finite");
	if (q->kind == GB_TORQUE_PERIODIC && !isfinite(q->phase))
		return gb_error_set(err, GB_EINVAL, "torque/phase", "phase must be finite");
	if (q->kind == GB_TORQUE_SQUARE && !(q->frequency > 0 && isfinite(q->frequency)))
		return gb_error_set(err, GB_EINVAL, "torque/frequency",
				    "frequency must be positive and finite");
	return GB_OK;
}

static double half_period(const gb_torque *q)
{
	return 0.5 / q->frequency;
}

long gb_torque_piece(const gb_torque *q, double tau)
{
	double k;

	if (q->kind == GB_TORQUE_NONE)
		return 0;
	if (tau < q->t_on)
		return -1;
	if (q->kind != GB_TORQUE_SQUARE)
		return 0;
	k = floor((tau - q->t_on) / half_period(q));
	/* Rounding may put tau = switch time one piece early: the switch time is the truth. */
	if (gb_torque_switch_after(q, (long)k) <= tau)
		k += 1;
	return (long)k;
}

double gb_torque_switch_after(const gb_torque *q, long k)
{
	if (q->kind == GB_TORQUE_NONE)
		return INFINITY;
	if (k < 0)
		return q->t_on > 0 ? q->t_on : INFINITY;
	if (q->kind != GB_TORQUE_SQUARE)
		return INFINITY;
	return q->t_on + (double)(k + 1) * half_period(q);
}

double gb_torque_value(const gb_torque *q, long k, double tau)
{
	if (k < 0)
		return 0;
	switch (q->kind) {
	case GB_TORQUE_NONE:
		return 0;
	case GB_TORQUE_CONSTANT:
		return q->amplitude;
	case GB_TORQUE_PERIODIC:
		return q->amplitude * sin(q->omega * tau + q->phase);
	case GB_TORQUE_SQUARE:
		return (k % 2 == 0) ? q->amplitude : -q->amplitude;
	}
	return 0;
}

void gb_torque_series(const gb_torque *q, long k, double tau, int order, double *mq)
{
	int j;

	for (j = 0; j <= order; j++)
		mq[j] = 0;
	if (k >= 0 && q->kind == GB_TORQUE_PERIODIC) {
		double th = q->omega * tau + q->phase;
		double ss = q->amplitude * sin(th), cc = q->amplitude * cos(th);
		double ep = 1;

		for (j = 0; j <= order; j++) {   /* d^j/dtau^j a sin(omega tau + phase) / j! */
			if (j > 0)
				ep *= q->omega / j;
			mq[j] = ep * ((j % 4 == 0) ? ss : (j % 4 == 1) ? cc : (j % 4 == 2) ? -ss : -cc);
		}
	} else {
		mq[0] = gb_torque_value(q, k, tau);   /* constant on the piece */
	}
}

int gb_torque_model_series(const gb_model *m, const gb_torque *q, long k, double tau,
			   const double *x, int order, double *coef)
{
	double mq[GB_MODEL_SERIES_MAX_ORDER + 1];

	if (order > GB_MODEL_SERIES_MAX_ORDER)
		return -1;
	if (q->kind == GB_TORQUE_NONE) {
		gb_model_series(m, tau, x, NULL, order, coef);
		return 0;
	}
	gb_torque_series(q, k, tau, order, mq);
	gb_model_series(m, tau, x, mq, order, coef);
	return 0;
}
