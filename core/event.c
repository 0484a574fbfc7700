/* event.c: sign changes of g over a step, located by GSL's Brent solver (event.h). */
#include "core/event.h"

#include <math.h>

#include <gsl/gsl_errno.h>
#include <gsl/gsl_roots.h>

typedef struct ev_call {
	gb_event *ev;   /* the event */
	gb_ode *ode;    /* its driver, for dense output */
} ev_call;

static double g_dense(double t, void *params)
{
	ev_call *c = params;

	gb_ode_dense(c->ode, t, c->ev->xbuf);
	return c->ev->g(t, c->ev->xbuf, c->ev->ctx);
}

void gb_event_start(gb_event *ev, const gb_ode *ode)
{
	ev->g_prev = ev->g(gb_ode_t(ode), gb_ode_x(ode), ev->ctx);
	ev->started = 1;
}

static int wanted(const gb_event *ev, double ga, double gb)
{
	if (ev->direction >= 0 && ga < 0 && gb >= 0)
		return 1;
	if (ev->direction <= 0 && ga > 0 && gb <= 0)
		return 1;
	return 0;
}

int gb_event_find(gb_event *ev, gb_ode *ode, double *t_cross, double *x_cross)
{
	double ta = gb_ode_t_prev(ode), tb = gb_ode_t(ode), ga = ev->g_prev;
	double gb = ev->g(tb, gb_ode_x(ode), ev->ctx), lo = ta, hi = tb, r = tb;
	ev_call call = { ev, ode };
	gsl_function F = { g_dense, &call };
	gsl_root_fsolver *s;
	int it, status = GSL_CONTINUE, found;

	if (!ev->started) {
		gb_event_start(ev, ode);
		return 0;
	}
	ev->g_prev = gb;
	found = wanted(ev, ga, gb);
	if (!found)
		return 0;
	if (gb == 0) {
		*t_cross = tb;
		gb_ode_dense(ode, tb, x_cross);
		return 1;
	}
	s = gsl_root_fsolver_alloc(gsl_root_fsolver_brent);
	if (s == NULL)
		return -1;
	if (gsl_root_fsolver_set(s, &F, ta, tb) != GSL_SUCCESS) {
		gsl_root_fsolver_free(s);
		return -1;
	}
	for (it = 0; it < 200 && status == GSL_CONTINUE; it++) {
		if (gsl_root_fsolver_iterate(s) != GSL_SUCCESS)
			break;
		r = gsl_root_fsolver_root(s);
		lo = gsl_root_fsolver_x_lower(s);
		hi = gsl_root_fsolver_x_upper(s);
		status = gsl_root_test_interval(lo, hi, 1e-12 * fmax(1.0, fabs(tb)), 4e-16);
	}
	gsl_root_fsolver_free(s);
	if (status != GSL_SUCCESS)
		return -1;
	*t_cross = r;
	gb_ode_dense(ode, r, x_cross);
	return 1;
}
