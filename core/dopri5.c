/*
 * dopri5.c: the Dormand-Prince 5(4) pair (Dormand and Prince 1980) with the dense output
 * of order 4 of Hairer, Norsett and Wanner (Solving ODEs I, II.6).
 *
 * Seven stages, the last of which is f at the new point (first same as last), so six RHS
 * evaluations per step: the driver hands k7 back as the next step's k1. The solution is
 * propagated with the fifth-order weights (local extrapolation); xerr is the difference
 * to the embedded fourth-order solution. Stiffness is detected as in Hairer's DOPRI5.
 *
 * Dense output on [t, t + h], theta in [0, 1], theta1 = 1 - theta:
 *   x(theta) = r1 + theta (r2 + theta1 (r3 + theta (r4 + theta1 r5)))
 * with r1 = x0, r2 = x1 - x0, r3 = h k1 - r2, r4 = r2 - h k7 - r3, r5 = h sum d_i k_i.
 */
#include "core/ode.h"

#include <math.h>
#include <stdlib.h>

static const double
	c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9,
	a21 = 1.0 / 5,
	a31 = 3.0 / 40, a32 = 9.0 / 40,
	a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9,
	a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561, a54 = -212.0 / 729,
	a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176,
	a65 = -5103.0 / 18656,
	a71 = 35.0 / 384, a73 = 500.0 / 1113, a74 = 125.0 / 192, a75 = -2187.0 / 6784,
	a76 = 11.0 / 84,
	e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200,
	e6 = 22.0 / 525, e7 = -1.0 / 40,
	d1 = -12715105075.0 / 11282082432, d3 = 87487479700.0 / 32700410799,
	d4 = -10690763975.0 / 1880347072, d5 = 701980252875.0 / 199316789632,
	d6 = -1453857185.0 / 822651844, d7 = 69997945.0 / 29380423;

typedef struct dopri5_state {
	size_t dim;                          /* dimension */
	double *k2, *k3, *k4, *k5, *k6, *y;  /* stages and the stage argument */
	double *r1, *r2, *r3, *r4, *r5;      /* dense output of the last step */
	double hlamb;                        /* h |lambda| estimate of the last step */
} dopri5_state;

static void *dopri5_alloc(size_t dim, const gb_ode_opts *opts)
{
	dopri5_state *s = calloc(1, sizeof *s);
	double *m;

	if (s == NULL)
		return NULL;
	m = calloc(11 * dim, sizeof *m);
	if (m == NULL) {
		free(s);
		return NULL;
	}
	s->k2 = m;
	s->k3 = m + dim;
	s->k4 = m + 2 * dim;
	s->k5 = m + 3 * dim;
	s->k6 = m + 4 * dim;
	s->y = m + 5 * dim;
	s->r1 = m + 6 * dim;
	s->r2 = m + 7 * dim;
	s->r3 = m + 8 * dim;
	s->r4 = m + 9 * dim;
	s->r5 = m + 10 * dim;
	s->dim = dim;
	return s;
}

/* One stage: f(t, y) into k, counted. */
static int stage(const gb_ode_system *sys, double t, const double *y, double *k,
		 unsigned long *nfe)
{
	++*nfe;
	return sys->f(t, y, k, sys->params);
}

static int dopri5_apply(void *state, const gb_ode_system *sys, double t, double h, double *x,
			double *xerr, const double *k1, double *k7, unsigned long *nfe)
{
	dopri5_state *s = state;
	size_t i, n = s->dim;
	double *y = s->y, num = 0, den;
	int rc;

	for (i = 0; i < n; i++)
		y[i] = x[i] + h * a21 * k1[i];
	rc = stage(sys, t + c2 * h, y, s->k2, nfe);
	if (rc != 0)
		return rc;
	for (i = 0; i < n; i++)
		y[i] = x[i] + h * (a31 * k1[i] + a32 * s->k2[i]);
	rc = stage(sys, t + c3 * h, y, s->k3, nfe);
	if (rc != 0)
		return rc;
	for (i = 0; i < n; i++)
		y[i] = x[i] + h * (a41 * k1[i] + a42 * s->k2[i] + a43 * s->k3[i]);
	rc = stage(sys, t + c4 * h, y, s->k4, nfe);
	if (rc != 0)
		return rc;
	for (i = 0; i < n; i++)
		y[i] = x[i] + h * (a51 * k1[i] + a52 * s->k2[i] + a53 * s->k3[i] + a54 * s->k4[i]);
	rc = stage(sys, t + c5 * h, y, s->k5, nfe);
	if (rc != 0)
		return rc;
	for (i = 0; i < n; i++)
		y[i] = x[i] + h * (a61 * k1[i] + a62 * s->k2[i] + a63 * s->k3[i] +
				   a64 * s->k4[i] + a65 * s->k5[i]);
	rc = stage(sys, t + h, y, s->k6, nfe);
	if (rc != 0)
		return rc;
	den = 0;
	for (i = 0; i < n; i++) {
		double yn = x[i] + h * (a71 * k1[i] + a73 * s->k3[i] + a74 * s->k4[i] +
				       a75 * s->k5[i] + a76 * s->k6[i]);

		den += (yn - y[i]) * (yn - y[i]);   /* y: the argument of k6, also at t + h */
		y[i] = yn;
	}
	rc = stage(sys, t + h, y, k7, nfe);
	if (rc != 0)
		return rc;
	for (i = 0; i < n; i++)
		num += (k7[i] - s->k6[i]) * (k7[i] - s->k6[i]);
	s->hlamb = den > 0 ? h * sqrt(num / den) : 0;
	for (i = 0; i < n; i++) {
		double dx = y[i] - x[i], bspl = h * k1[i] - dx;

		xerr[i] = h * (e1 * k1[i] + e3 * s->k3[i] + e4 * s->k4[i] + e5 * s->k5[i] +
			       e6 * s->k6[i] + e7 * k7[i]);
		s->r1[i] = x[i];
		s->r2[i] = dx;
		s->r3[i] = bspl;
		s->r4[i] = dx - h * k7[i] - bspl;
		s->r5[i] = h * (d1 * k1[i] + d3 * s->k3[i] + d4 * s->k4[i] + d5 * s->k5[i] +
				d6 * s->k6[i] + d7 * k7[i]);
		x[i] = y[i];
	}
	return 0;
}

static void dopri5_dense(const void *state, double theta, double *xout)
{
	const dopri5_state *s = state;
	double theta1 = 1 - theta;
	size_t i;

	for (i = 0; i < s->dim; i++)
		xout[i] = s->r1[i] + theta * (s->r2[i] + theta1 * (s->r3[i] + theta *
				(s->r4[i] + theta1 * s->r5[i])));
}

/*
 * Hairer's stiffness test: k6 and k7 are f at two points of t + h, so
 * |k7 - k6| / |x_new - y6| estimates |lambda| along the step; h |lambda| beyond the
 * stability boundary of the method (3.25) means the step is held back by stability.
 */
static double dopri5_stiffness(const void *state)
{
	return ((const dopri5_state *)state)->hlamb;
}

static void dopri5_free(void *state)
{
	dopri5_state *s = state;

	if (s == NULL)
		return;
	free(s->k2);
	free(s);
}

const gb_stepper_type gb_stepper_dopri5 = {
	.name = "dopri5",
	.restorable = 1,
	.order = 5,
	.adaptive = 1,
	.fsal = 1,
	.dense_order = 4,
	.alloc = dopri5_alloc,
	.apply = dopri5_apply,
	.dense = dopri5_dense,
	.reset = NULL,
	.free = dopri5_free,
	.stiffness = dopri5_stiffness,
	.stiff_limit = 3.25,
};
