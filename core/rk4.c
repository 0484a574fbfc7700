/*
 * rk4.c: the classical fourth-order Runge-Kutta method, fixed step.
 *
 * Four RHS evaluations per step: k1 is f at the start (the previous step's end value,
 * kept by the driver), and f at the end, k5 = f(t + h, x_new), is handed back as the next
 * step's k1 and for Hermite dense output.
 *
 * Local error estimate: with k5 the weights (1/6, 1/3, 1/3, 0, 1/6) give a third-order
 * companion solution (they satisfy the four order conditions up to order 3), so
 * xerr = x_rk4 - x_3 = h/6 (k4 - k5) estimates the companion's local error, O(h^4): an
 * upper bound for RK4's own O(h^5) local error when h is small, and free of cost.
 */
#include "core/ode.h"

#include <stdlib.h>

typedef struct rk4_state {
	size_t dim;       /* dimension */
	double *k2, *k3, *k4, *y;  /* stages and the stage argument */
} rk4_state;

static void *rk4_alloc(size_t dim, const gb_ode_opts *opts)
{
	rk4_state *s = calloc(1, sizeof *s);

	if (s == NULL)
		return NULL;
	s->k2 = calloc(4 * dim, sizeof *s->k2);
	if (s->k2 == NULL) {
		free(s);
		return NULL;
	}
	s->k3 = s->k2 + dim;
	s->k4 = s->k2 + 2 * dim;
	s->y = s->k2 + 3 * dim;
	s->dim = dim;
	return s;
}

static int rk4_apply(void *state, const gb_ode_system *sys, double t, double h, double *x,
		     double *xerr, const double *k1, double *k5, unsigned long *nfe)
{
	rk4_state *s = state;
	size_t i, n = s->dim;
	int rc;

	for (i = 0; i < n; i++)
		s->y[i] = x[i] + 0.5 * h * k1[i];
	rc = sys->f(t + 0.5 * h, s->y, s->k2, sys->params);
	++*nfe;
	if (rc != 0)
		return rc;
	for (i = 0; i < n; i++)
		s->y[i] = x[i] + 0.5 * h * s->k2[i];
	rc = sys->f(t + 0.5 * h, s->y, s->k3, sys->params);
	++*nfe;
	if (rc != 0)
		return rc;
	for (i = 0; i < n; i++)
		s->y[i] = x[i] + h * s->k3[i];
	rc = sys->f(t + h, s->y, s->k4, sys->params);
	++*nfe;
	if (rc != 0)
		return rc;
	for (i = 0; i < n; i++)
		s->y[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * (s->k2[i] + s->k3[i]) + s->k4[i]);
	rc = sys->f(t + h, s->y, k5, sys->params);
	++*nfe;
	if (rc != 0)
		return rc;
	for (i = 0; i < n; i++) {
		xerr[i] = h / 6.0 * (s->k4[i] - k5[i]);
		x[i] = s->y[i];
	}
	return 0;
}

static void rk4_free(void *state)
{
	rk4_state *s = state;

	if (s == NULL)
		return;
	free(s->k2);
	free(s);
}

const gb_stepper_type gb_stepper_rk4 = {
	.name = "rk4",
	.restorable = 1,
	.order = 4,
	.adaptive = 0,
	.fsal = 1,
	.dense_order = 3,   /* cubic Hermite, done by the driver */
	.alloc = rk4_alloc,
	.apply = rk4_apply,
	.dense = NULL,
	.reset = NULL,
	.free = rk4_free,
};
