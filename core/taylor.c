/*
 * taylor.c: a Taylor-series method of adaptive order and step (Jorba and Zou, "A software
 * package for the numerical integration of ODEs by means of high-order Taylor methods",
 * Experimental Mathematics 14, 2005), on the series the system provides (sys->series:
 * for the model, gb_model_series, automatic differentiation of the right-hand side).
 *
 * Order from the tolerance: p = ceil(-ln(tol)) + 1 with tol = rtol, within [6, 30]
 * (p = 25 at 1e-10, 29 at 1e-12). Jorba and Zou's p = -ln(tol) / 2 + 1 minimises the
 * cost when a step costs ~p^2; here the step is limited by the radius of convergence of
 * the series (the steps barely change with the tolerance: some 1800-2300 over 20 T on the
 * periodic case, against 1200-16000 for rk8pd) and a step has a large part linear in p
 * (the driver, the step-size norms, Horner), so twice that order ran faster. Checked
 * again on the paper-size diagram at rtol 1e-6 after the series took its momentum form
 * (`gimbal bench analyses --quick --diagram --method taylor --rtol 1e-6` with the order
 * forced, CPU seconds of 2 x 61 values): p = 12: 2.81, 13: 2.70, 15 (the rule): 2.72,
 * 18: 2.82, 21: 3.23, a flat optimum the rule sits in. Speed-up over rk8pd at equal
 * error (CPU time, `gimbal bench integrators`, errors 1e-6..1e-12): 2.2-2.9 on the
 * periodic case, 2.1-3.2 on the chaotic one.
 *
 * Step from the last two coefficients, in the weighted max norm of
 * the driver's weights w_i = atol + rtol |x_i|:
 *   rho_j = (1 / max_i |c_{j,i}| / w_i)^(1/j),  j = p-1, p,
 *   h = min(rho_{p-1}, rho_p) exp(-0.7 / (p - 1))        (Jorba and Zou's safety factor),
 * so the last term c_p h^p of the series stays below the tolerance (the terms decrease
 * geometrically with ratio about h / rho). The method controls its own step (evolve):
 * there is nothing to reject, a step only fails when the series is not finite. xerr is
 * the last term c_p h^p, an upper estimate of the truncation error sum_{k>p} c_k h^k.
 *
 * Dense output evaluates the step's series at theta h (Horner), of the step's order: the
 * same polynomial as the step itself, so sampled values and section times are exact to
 * the tolerance. One series per step is counted as one RHS evaluation (its cost is that
 * of about p^2 / 2 convolution terms of some twenty series, not one RHS).
 */
#include "core/ode.h"

#include <math.h>
#include <stdlib.h>

#define TAYLOR_ORDER_MIN 6
#define TAYLOR_ORDER_MAX 30

typedef struct taylor_state {
	size_t dim;      /* dimension of x */
	int p;           /* order */
	double rtol;     /* relative tolerance */
	double atol;     /* absolute tolerance */
	double hmax;     /* largest step, 0 for none */
	double safety;   /* exp(-0.7 / (p - 1)) */
	double h;        /* length of the last accepted step (for dense output) */
	double *coef;    /* its series, (p + 1) * dim, coef[k * dim + i] */
} taylor_state;

/* The order for rtol: ceil(-ln rtol) + 1 within [TAYLOR_ORDER_MIN, TAYLOR_ORDER_MAX]. */
static int taylor_order_for(const gb_ode_opts *opts)
{
	double p = ceil(-log(opts->rtol)) + 1;

	return (int)fmin(TAYLOR_ORDER_MAX, fmax(TAYLOR_ORDER_MIN, p));
}

static void *taylor_alloc(size_t dim, const gb_ode_opts *opts)
{
	taylor_state *s = calloc(1, sizeof *s);

	if (s == NULL)
		return NULL;
	s->p = taylor_order_for(opts);
	s->dim = dim;
	s->rtol = opts->rtol;
	s->atol = opts->atol;
	s->hmax = opts->hmax;
	s->safety = exp(-0.7 / (s->p - 1));
	s->coef = calloc((size_t)(s->p + 1) * dim, sizeof *s->coef);
	if (s->coef == NULL) {
		free(s);
		return NULL;
	}
	return s;
}

static void taylor_free(void *state)
{
	taylor_state *s = state;

	if (s == NULL)
		return;
	free(s->coef);
	free(s);
}

/* The series of the last step at offset dt, by Horner. */
static void taylor_eval(const taylor_state *s, double dt, double *x)
{
	size_t i, n = s->dim;
	int k;

	for (i = 0; i < n; i++) {
		double y = s->coef[(size_t)s->p * n + i];

		for (k = s->p - 1; k >= 0; k--)
			y = y * dt + s->coef[(size_t)k * n + i];
		x[i] = y;
	}
}

/* (1 / |c_j|_w)^(1/j), the radius that coefficient j allows; INFINITY when it is 0. */
static double taylor_radius(const taylor_state *s, const double *x, int j)
{
	double nrm = 0;
	size_t i;

	for (i = 0; i < s->dim; i++)
		nrm = fmax(nrm, fabs(s->coef[(size_t)j * s->dim + i]) /
				(s->atol + s->rtol * fabs(x[i])));
	return nrm > 0 ? pow(nrm, -1.0 / j) : INFINITY;
}

static int taylor_evolve(void *state, const gb_ode_system *sys, double *t, double t_stop,
			 double *x, double *xerr, double *h, unsigned long *nfe,
			 unsigned long *rejected)
{
	taylor_state *s = state;
	double span = t_stop - *t, hs, ep;
	size_t i, n = s->dim;
	int rc, k, last = 0;

	(void)rejected;          /* a step is never rejected, only failed */
	rc = sys->series(*t, x, s->p, s->coef, sys->params);
	++*nfe;
	if (rc != 0)
		return rc;
	for (i = 0; i < (size_t)(s->p + 1) * n; i++)
		if (!isfinite(s->coef[i]))
			return 1;
	hs = fmin(taylor_radius(s, x, s->p - 1), taylor_radius(s, x, s->p)) * s->safety;
	if (!isfinite(hs))      /* a polynomial solution: the series is exact */
		hs = span;
	if (s->hmax > 0)        /* the driver's trial *h is not used: the series sets h */
		hs = fmin(hs, s->hmax);
	if (*t + 1.01 * hs >= t_stop) {   /* land on t_stop, no sliver left over */
		hs = span;
		last = 1;
	}
	if (hs <= 1e-14 * fmax(fabs(*t), 1.0))
		return 1;
	taylor_eval(s, hs, x);
	for (ep = 1, k = 0; k < s->p; k++)
		ep *= hs;
	for (i = 0; i < n; i++)
		xerr[i] = s->coef[(size_t)s->p * n + i] * ep;
	s->h = hs;
	*t = last ? t_stop : *t + hs;
	*h = hs;
	return 0;
}

static void taylor_dense(const void *state, double theta, double *xout)
{
	const taylor_state *s = state;

	taylor_eval(s, theta * s->h, xout);
}

const gb_stepper_type gb_stepper_taylor = {
	.name = "taylor",
	.restorable = 1,
	.order = 25,             /* at rtol 1e-10 (the API's default); the order used
				  * follows rtol: order_for */
	.adaptive = 1,
	.fsal = 0,
	.dense_order = 25,       /* that of the step: order_for, as above */
	.alloc = taylor_alloc,
	.apply = NULL,
	.dense = taylor_dense,
	.reset = NULL,
	.free = taylor_free,
	.prepare_dense = NULL,
	.err_norm = NULL,
	.evolve = taylor_evolve,
	.stiffness = NULL,
	.stiff_limit = 0,
	.needs_series = 1,
	.order_for = taylor_order_for,
};
