/*
 * variational.h: the tangent dynamics of the model, integrated with the state on the
 * same steps: the basis of Lyapunov exponents, Floquet multipliers and Newton's method
 * (shooting).
 *
 *   x'   = f(x, tau)                      state, 3
 *   Phi' = J(x, tau) Phi,  Phi(0) = I     fundamental matrix, 3x3 row-major
 *   s'   = J(x, tau) s + df/dgamma        sensitivity to gamma (optional), 3
 *   D'   = trace J(x, tau)                divergence integral (optional), 1
 *
 * packed as y = (x, Phi, s, D): dimension 12, plus 3 with the sensitivity, plus 1 with the
 * divergence (an independent check of Lyapunov sums: sum of exponents = mean of trace J). The Jacobian is
 * the analytic gb_model_jacobian with the torque value of the current piece.
 */
#ifndef GB_VARIATIONAL_H
#define GB_VARIATIONAL_H

#include <stddef.h>

#include "core/model.h"
#include "core/ode.h"
#include "core/torque.h"

typedef struct gb_variational {
	const gb_model *model;    /* borrowed */
	const gb_torque *torque;  /* borrowed, may be NULL (no torque) */
	long piece;               /* torque piece, maintained by the caller at switches */
	int with_gamma;           /* 1: also integrate s = dx/dgamma */
	int with_divergence;      /* 1: also integrate D = integral of trace J (last slot) */
	gb_forcing forcing;       /* sin(eta tau) of the stages (gb_variational_system
				   * initialises it) */
} gb_variational;

/* Dimension of the packed system: 12, + 3 with the gamma sensitivity, + 1 with D. */
size_t gb_variational_dim(const gb_variational *v);

/* The ODE system of the packed variables (params = v, borrowed; its forcing cache is
 * reset). */
gb_ode_system gb_variational_system(gb_variational *v);

/* Pack y = (x0, I, 0, 0) for the start of a run. */
void gb_variational_init(const gb_variational *v, const double x0[3], double *y);

#endif
