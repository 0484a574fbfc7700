/*
 * gsl_steppers.c: GSL's odeiv2 methods behind the gimbal stepper interface, so that a
 * job can name the well-known library and a benchmark compares like with like.
 *
 * Each method runs as GSL users run it: gsl_odeiv2_driver_alloc_y_new sets up the
 * stepper, GSL's standard control (|err_i| <= atol + rtol |y_i|, max norm) and its evolve
 * loop, and every step is one gsl_odeiv2_evolve_apply towards the stop time, which GSL
 * lands on exactly. The driver of ode.c only counts, samples (cubic Hermite) and stops.
 * RHS and Jacobian calls go through trampolines that count them.
 *
 * msbdf needs the Jacobian: the system's analytic one when given, else central finite
 * differences (2 dim evaluations, counted).
 */
#include "core/ode.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>

typedef struct gsl_state {
	size_t dim;                       /* dimension */
	const gsl_odeiv2_step_type *type; /* GSL's method */
	gsl_odeiv2_system gsys;           /* trampolines, params = this state */
	gsl_odeiv2_driver *drv;           /* step, control and evolve objects */
	const gb_ode_system *sys;         /* the system of the current call, borrowed */
	unsigned long *nfe;               /* counter of the current call */
	double *xp, *fp, *fm;             /* finite-difference scratch */
	int failed;                       /* the RHS failed inside GSL (its sign) */
} gsl_state;

static int tramp_f(double t, const double y[], double f[], void *params)
{
	gsl_state *s = params;
	int rc;

	++*s->nfe;
	rc = s->sys->f(t, y, f, s->sys->params);
	if (rc != 0) {
		s->failed = rc;
		return rc < 0 ? GSL_EBADFUNC : GSL_FAILURE;
	}
	return GSL_SUCCESS;
}

static int tramp_jac(double t, const double y[], double *dfdy, double dfdt[], void *params)
{
	gsl_state *s = params;
	size_t i, j, n = s->dim;
	int rc = 0;

	if (s->sys->jac != NULL) {
		rc = s->sys->jac(t, y, dfdy, dfdt, s->sys->params);
	} else {
		for (j = 0; j <= n && rc == 0; j++) {   /* j == n: d/dt */
			double yj = j < n ? y[j] : t, hj = 1e-7 * fmax(1.0, fabs(yj));

			memcpy(s->xp, y, n * sizeof *y);
			if (j < n)
				s->xp[j] = yj + hj;
			rc |= s->sys->f(j < n ? t : t + hj, s->xp, s->fp, s->sys->params);
			if (j < n)
				s->xp[j] = yj - hj;
			rc |= s->sys->f(j < n ? t : t - hj, s->xp, s->fm, s->sys->params);
			*s->nfe += 2;
			for (i = 0; i < n; i++) {
				double dv = (s->fp[i] - s->fm[i]) / (2 * hj);

				if (j < n)
					dfdy[i * n + j] = dv;
				else
					dfdt[i] = dv;
			}
		}
	}
	if (rc != 0) {
		s->failed = rc;
		return rc < 0 ? GSL_EBADFUNC : GSL_FAILURE;
	}
	return GSL_SUCCESS;
}

static void *gsl_alloc_type(const gsl_odeiv2_step_type *type, size_t dim,
			    const gb_ode_opts *opts)
{
	gsl_state *s = calloc(1, sizeof *s);
	double h0 = opts->h > 0 ? opts->h : 1e-6;

	if (s == NULL)
		return NULL;
	s->xp = calloc(3 * dim, sizeof *s->xp);
	if (s->xp == NULL)
		goto fail;
	s->fp = s->xp + dim;
	s->fm = s->xp + 2 * dim;
	s->dim = dim;
	s->type = type;
	s->gsys.function = tramp_f;
	s->gsys.jacobian = tramp_jac;
	s->gsys.dimension = dim;
	s->gsys.params = s;
	/* GSL's error handler aborts by default; core never aborts, so callers of core must
	 * have turned it off (gb_ode_new does, see below). */
	s->drv = gsl_odeiv2_driver_alloc_y_new(&s->gsys, type, h0, opts->atol, opts->rtol);
	if (s->drv == NULL)
		goto fail;
	return s;
fail:
	free(s->xp);
	free(s);
	return NULL;
}

static void gsl_reset(void *state)
{
	gsl_state *s = state;

	gsl_odeiv2_driver_reset(s->drv);
}

static void gsl_free(void *state)
{
	gsl_state *s = state;

	if (s == NULL)
		return;
	gsl_odeiv2_driver_free(s->drv);
	free(s->xp);
	free(s);
}

static int gsl_evolve(void *state, const gb_ode_system *sys, double *t, double t_stop,
		      double *x, double *xerr, double *h, unsigned long *nfe,
		      unsigned long *rejected)
{
	gsl_state *s = state;
	gsl_odeiv2_evolve *e = s->drv->e;
	unsigned long failed0 = e->failed_steps;
	int rc;

	s->sys = sys;
	s->nfe = nfe;
	s->failed = 0;
	rc = gsl_odeiv2_evolve_apply(e, s->drv->c, s->drv->s, &s->gsys, t, t_stop, h, x);
	*rejected += e->failed_steps - failed0;
	if (s->failed < 0)
		return -1;
	if (rc != GSL_SUCCESS)
		return 1;
	memcpy(xerr, e->yerr, s->dim * sizeof *xerr);
	return 0;
}

#define GB_GSL_STEPPER(ident, gsltype, ord)                                          \
	static void *ident##_alloc(size_t dim, const gb_ode_opts *opts)               \
	{                                                                             \
		return gsl_alloc_type(gsltype, dim, opts);                            \
	}                                                                             \
	const gb_stepper_type gb_stepper_##ident = {                                  \
		.name = #ident, .order = ord, .adaptive = 1, .fsal = 0,               \
		.dense_order = 3, .alloc = ident##_alloc, .apply = NULL,              \
		.dense = NULL, .reset = gsl_reset, .free = gsl_free,                  \
		.prepare_dense = NULL, .err_norm = NULL, .evolve = gsl_evolve,        \
	}

GB_GSL_STEPPER(rk8pd, gsl_odeiv2_step_rk8pd, 8);
GB_GSL_STEPPER(rkf45, gsl_odeiv2_step_rkf45, 5);
GB_GSL_STEPPER(rkck, gsl_odeiv2_step_rkck, 5);
GB_GSL_STEPPER(msadams, gsl_odeiv2_step_msadams, 12);
GB_GSL_STEPPER(msbdf, gsl_odeiv2_step_msbdf, 5);
