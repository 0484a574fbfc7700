/*
 * ode.c: the driver that steps any gb_stepper_type.
 *
 * Adaptive methods: error norm of Hairer, Norsett and Wanner (Solving ODEs I, II.4),
 *   err = sqrt(1/n sum (xerr_i / (atol + rtol max(|x_i|, |xnew_i|)))^2),
 * accepted when err <= 1, with a PI step-size controller (Gustafsson; the constants of
 * Hairer's dopri5: beta = 0.04, safety 0.9, step ratio within [0.2, 10]) and Hairer's
 * automatic first step. Fixed-step methods split the way to each stop time into equal
 * steps no longer than h, so they too land exactly on every stop.
 *
 * Invariants: x, dxdt hold the state and f at t; x_prev, dxdt_prev at t_prev; after a
 * successful gb_ode_step the stepper's dense data belong to [t_prev, t].
 */
#include "core/ode.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_errno.h>

struct gb_ode {
	const gb_stepper_type *type;  /* the method */
	void *state;                  /* its workspace */
	const gb_ode_system *sys;     /* borrowed */
	gb_ode_opts opts;             /* copy of the options */
	size_t dim;                   /* sys->dim */
	double t;                     /* current time */
	double t_prev;                /* start of the last accepted step */
	double h;                     /* next trial step (adaptive) */
	double facold;                /* previous error norm, for the PI controller */
	int last_rejected;            /* the previous attempt was rejected */
	int dense_ready;              /* the stepper's dense data of the last step are made */
	int dxdt_ok, dxdt_prev_ok;    /* dxdt, dxdt_prev hold f (self-stepping methods make
				       * them only when dense output asks) */
	double *sk;                   /* error weights of the last attempt */
	double seg_t0, seg_stop;      /* fixed steps: the way from seg_t0 to seg_stop ... */
	double seg_n, seg_k;          /* ... is seg_n equal steps, seg_k of them taken; times
				       * are seg_t0 + k (seg_stop - seg_t0) / seg_n, never sums */
	double *x, *dxdt;             /* state and derivative at t */
	double *x_prev, *dxdt_prev;   /* at t_prev */
	double *xtry, *dxdt_try, *xerr;  /* trial step */
	gb_ode_stats stats;           /* counters */
	double *mem;                  /* one block holding the eight vectors above */
	unsigned long nonstiff;       /* consecutive steps whose stiffness test was quiet */
};

static const gb_stepper_type *const steppers[] = {
	&gb_stepper_rk4, &gb_stepper_dopri5, &gb_stepper_dop853,
	&gb_stepper_rk8pd, &gb_stepper_rkf45, &gb_stepper_rkck, &gb_stepper_msadams,
	&gb_stepper_msbdf, &gb_stepper_taylor, NULL
};

const char *const gb_stepper_names[] = {
	"rk4", "dopri5", "dop853", "rk8pd", "rkf45", "rkck", "msadams", "msbdf", "taylor", NULL
};

int gb_stepper_order(const gb_stepper_type *type, const gb_ode_opts *opts)
{
	return type->order_for != NULL ? type->order_for(opts) : type->order;
}

const gb_stepper_type *gb_stepper_find(const char *name)
{
	int i;

	if (name == NULL)
		return NULL;
	for (i = 0; steppers[i] != NULL; i++)
		if (strcmp(steppers[i]->name, name) == 0)
			return steppers[i];
	return NULL;
}

gb_ode *gb_ode_new(const gb_stepper_type *type, const gb_ode_system *sys,
		   const gb_ode_opts *opts, gb_error *err)
{
	gb_ode *ode = NULL;
	size_t n;

	if (type == NULL || sys == NULL || sys->f == NULL || sys->dim == 0 || opts == NULL) {
		gb_error_set(err, GB_EINVAL, "integrator", "incomplete integrator set-up");
		return NULL;
	}
	if (type->adaptive && !(opts->rtol > 0 && opts->atol > 0 && isfinite(opts->rtol) &&
				isfinite(opts->atol))) {
		gb_error_set(err, GB_EINVAL, "integrator/rtol",
			     "rtol and atol must be positive and finite");
		return NULL;
	}
	if (type->needs_series && sys->series == NULL) {
		gb_error_set(err, GB_EINVAL, "integrator/method", "the method %s needs the Taylor "
			     "series of the right-hand side, which this analysis does not provide",
			     type->name);
		return NULL;
	}
	if (!type->adaptive && !(opts->h > 0 && isfinite(opts->h))) {
		gb_error_set(err, GB_EINVAL, "integrator/h", "the step h must be positive and finite");
		return NULL;
	}
	if (!(opts->hmax >= 0) || !isfinite(opts->hmax)) {
		gb_error_set(err, GB_EINVAL, "integrator/hmax", "hmax must be non-negative and finite");
		return NULL;
	}
	/* GSL's default error handler aborts the process; core must never abort. Turning it
	 * off is process-wide and idempotent; every GSL call here checks its status. */
	gsl_set_error_handler_off();
	n = sys->dim;
	ode = calloc(1, sizeof *ode);
	if (ode == NULL)
		goto nomem;
	ode->type = type;
	ode->mem = calloc(8 * n, sizeof *ode->mem);
	if (ode->mem == NULL)
		goto nomem;
	ode->x = ode->mem;
	ode->dxdt = ode->x + n;
	ode->x_prev = ode->x + 2 * n;
	ode->dxdt_prev = ode->x + 3 * n;
	ode->xtry = ode->x + 4 * n;
	ode->dxdt_try = ode->x + 5 * n;
	ode->xerr = ode->x + 6 * n;
	ode->sk = ode->x + 7 * n;
	ode->state = type->alloc(n, opts);
	if (ode->state == NULL)
		goto nomem;
	ode->sys = sys;
	ode->opts = *opts;
	ode->dim = n;
	ode->stats.h_min = INFINITY;
	return ode;
nomem:
	gb_ode_free(ode);
	gb_error_set(err, GB_ENOMEM, "", "out of memory for the integrator");
	return NULL;
}

void gb_ode_free(gb_ode *ode)
{
	if (ode == NULL)
		return;
	if (ode->state != NULL)
		ode->type->free(ode->state);
	free(ode->mem);
	free(ode);
}

static int all_finite(const double *x, size_t n)
{
	size_t i;

	for (i = 0; i < n; i++)
		if (!isfinite(x[i]))
			return 0;
	return 1;
}

/* Weighted RMS norm of v with the scale of x0 and x1 (Hairer's sk). */
static double wnorm(const gb_ode *ode, const double *v, const double *x0, const double *x1)
{
	double s = 0;
	size_t i;

	for (i = 0; i < ode->dim; i++) {
		double sk = ode->opts.atol + ode->opts.rtol * fmax(fabs(x0[i]), fabs(x1[i]));
		double q = v[i] / sk;

		s += q * q;
	}
	return sqrt(s / (double)ode->dim);
}

/* The error norm of the trial step: the method's own, or the RMS of xerr / sk. */
static double error_norm(gb_ode *ode)
{
	size_t i;

	if (ode->type->err_norm == NULL)
		return wnorm(ode, ode->xerr, ode->x, ode->xtry);
	for (i = 0; i < ode->dim; i++)
		ode->sk[i] = ode->opts.atol +
			     ode->opts.rtol * fmax(fabs(ode->x[i]), fabs(ode->xtry[i]));
	return ode->type->err_norm(ode->state, ode->sk, ode->dim);
}

/*
 * Hairer's initial step (Solving ODEs I, II.4): h0 from |x| / |f|, one explicit Euler
 * step to estimate the second derivative, h1 = (0.01 / max(|f|, |f'|))^(1/(p+1)).
 * Uses xtry and dxdt_try as scratch; one RHS evaluation.
 */
static int initial_step(gb_ode *ode, double span, double *h_out)
{
	size_t i, n = ode->dim;
	double d0 = wnorm(ode, ode->x, ode->x, ode->x);
	double d1 = wnorm(ode, ode->dxdt, ode->x, ode->x);
	double h0, d2, h1, dmax;
	int rc;

	h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
	h0 = fmin(h0, span);
	for (i = 0; i < n; i++)
		ode->xtry[i] = ode->x[i] + h0 * ode->dxdt[i];
	rc = ode->sys->f(ode->t + h0, ode->xtry, ode->dxdt_try, ode->sys->params);
	ode->stats.nfe++;
	if (rc != 0)
		return rc;
	for (i = 0; i < n; i++)
		ode->xerr[i] = ode->dxdt_try[i] - ode->dxdt[i];
	d2 = wnorm(ode, ode->xerr, ode->x, ode->x) / h0;
	dmax = fmax(d1, d2);
	h1 = (dmax <= 1e-15) ? fmax(1e-6, h0 * 1e-3)
			     : pow(0.01 / dmax, 1.0 / (ode->type->order + 1));
	*h_out = fmin(100 * h0, h1);
	return 0;
}

gb_status gb_ode_reset(gb_ode *ode, double t, const double *x)
{
	int rc;

	if (!isfinite(t) || !all_finite(x, ode->dim))
		return GB_EINVAL;
	memcpy(ode->x, x, ode->dim * sizeof *x);
	ode->t = ode->t_prev = t;
	rc = ode->sys->f(t, ode->x, ode->dxdt, ode->sys->params);
	ode->stats.nfe++;
	if (rc != 0 || !all_finite(ode->dxdt, ode->dim))
		return GB_ENONFINITE;
	memcpy(ode->x_prev, ode->x, ode->dim * sizeof *x);
	memcpy(ode->dxdt_prev, ode->dxdt, ode->dim * sizeof *x);
	ode->h = ode->type->adaptive ? 0 : ode->opts.h;
	ode->facold = 1e-4;
	ode->last_rejected = 0;
	ode->dxdt_ok = ode->dxdt_prev_ok = 1;
	ode->seg_stop = NAN;               /* no way to a stop under way */
	ode->seg_n = ode->seg_k = 0;
	if (ode->type->reset != NULL)
		ode->type->reset(ode->state);
	return GB_OK;
}

gb_status gb_ode_set_state(gb_ode *ode, const double *x)
{
	memcpy(ode->x, x, ode->dim * sizeof *x);
	/* The last step's dense data describe the old state: Hermite from here on. */
	memcpy(ode->x_prev, x, ode->dim * sizeof *x);
	ode->t_prev = ode->t;
	return gb_ode_refresh(ode);
}

gb_status gb_ode_refresh(gb_ode *ode)
{
	int rc = ode->sys->f(ode->t, ode->x, ode->dxdt, ode->sys->params);

	ode->stats.nfe++;
	if (rc != 0 || !all_finite(ode->dxdt, ode->dim))
		return GB_ENONFINITE;
	ode->dxdt_ok = 1;
	if (ode->type->reset != NULL)
		ode->type->reset(ode->state);
	return GB_OK;
}

/* Accept the trial step of size h: shift the state, update the statistics. */
static void accept(gb_ode *ode, double h, double t_new)
{
	size_t i, n = ode->dim;
	double *p, e = 0;

	p = ode->x_prev; ode->x_prev = ode->x; ode->x = ode->xtry; ode->xtry = p;
	p = ode->dxdt_prev; ode->dxdt_prev = ode->dxdt; ode->dxdt = ode->dxdt_try;
	ode->dxdt_try = p;
	ode->t_prev = ode->t;
	ode->t = t_new;
	ode->dense_ready = ode->type->prepare_dense == NULL;
	ode->dxdt_prev_ok = ode->dxdt_ok;
	ode->dxdt_ok = ode->type->evolve == NULL;
	ode->stats.accepted++;
	ode->stats.h_min = fmin(ode->stats.h_min, h);
	ode->stats.h_max = fmax(ode->stats.h_max, h);
	for (i = 0; i < n; i++)      /* every stepper fills xerr (see ode.h) */
		e = fmax(e, fabs(ode->xerr[i]));
	/* Hairer's counting: a stiff step adds to the run, six non-stiff ones in a row end it. */
	if (ode->type->stiffness != NULL) {
		if (ode->type->stiffness(ode->state) > ode->type->stiff_limit) {
			ode->stats.stiff_steps++;
			ode->stats.stiff_run_now++;
			ode->nonstiff = 0;
			if (ode->stats.stiff_run_now > ode->stats.stiff_run)
				ode->stats.stiff_run = ode->stats.stiff_run_now;
		} else if (++ode->nonstiff >= 6) {
			ode->stats.stiff_run_now = 0;
		}
	}
	ode->stats.err_sum += e;
	ode->stats.err_max = fmax(ode->stats.err_max, e);
}

static gb_status step_fixed(gb_ode *ode, double t_stop)
{
	double t_new, h;
	int rc;

	if (t_stop != ode->seg_stop || ode->seg_k >= ode->seg_n) {
		/* A new way to a stop: split it into equal steps no longer than h. */
		double span = t_stop - ode->t;

		ode->seg_t0 = ode->t;
		ode->seg_stop = t_stop;
		ode->seg_n = fmax(1.0, ceil(span / ode->opts.h * (1 - 1e-12)));
		ode->seg_k = 0;
	}
	t_new = (ode->seg_k + 1 >= ode->seg_n) ? t_stop
		: ode->seg_t0 + (ode->seg_k + 1) * (t_stop - ode->seg_t0) / ode->seg_n;
	h = t_new - ode->t;
	memcpy(ode->xtry, ode->x, ode->dim * sizeof *ode->x);
	rc = ode->type->apply(ode->state, ode->sys, ode->t, h, ode->xtry, ode->xerr, ode->dxdt,
			      ode->dxdt_try, &ode->stats.nfe);
	if (rc != 0 || !all_finite(ode->xtry, ode->dim) || !all_finite(ode->dxdt_try, ode->dim))
		return rc < 0 ? GB_EINVAL : GB_ENONFINITE;
	/* Statistics get the nominal step; the time difference carries rounding of t. */
	accept(ode, (t_stop - ode->seg_t0) / ode->seg_n, t_new);
	ode->seg_k += 1;
	return GB_OK;
}

static gb_status step_adaptive(gb_ode *ode, double t_stop)
{
	const double beta = 0.04, safe = 0.9, facc1 = 1 / 0.2, facc2 = 1 / 10.0;
	const double expo1 = 1.0 / ode->type->order - 0.75 * beta;  /* order of the pair: p - 1 */
	double span = t_stop - ode->t;
	double hmax = ode->opts.hmax > 0 ? ode->opts.hmax : span;
	int rc;

	if (ode->h <= 0) {
		double h0 = ode->opts.h;

		if (h0 <= 0) {
			rc = initial_step(ode, span, &h0);
			if (rc != 0)
				return rc < 0 ? GB_EINVAL : GB_ENONFINITE;
		}
		ode->h = h0;
	}
	for (;;) {
		double h = fmin(ode->h, hmax), err, fac11, fac, hnew, t_new;
		int last = 0;

		if (ode->t + 1.01 * h >= t_stop) {  /* land on t_stop, no sliver left over */
			h = span;
			last = 1;
		}
		if (h <= 1e-14 * fmax(fabs(ode->t), 1.0))
			return GB_ESTEP;
		if (ode->opts.max_steps > 0 &&
		    ode->stats.accepted + ode->stats.rejected >= ode->opts.max_steps)
			return GB_ESTEP;
		memcpy(ode->xtry, ode->x, ode->dim * sizeof *ode->x);
		rc = ode->type->apply(ode->state, ode->sys, ode->t, h, ode->xtry, ode->xerr,
				      ode->dxdt, ode->dxdt_try, &ode->stats.nfe);
		if (rc < 0)
			return GB_EINVAL;
		if (rc > 0 || !all_finite(ode->xtry, ode->dim) ||
		    !all_finite(ode->dxdt_try, ode->dim) || !all_finite(ode->xerr, ode->dim)) {
			ode->stats.rejected++;       /* retry with a much smaller step */
			ode->h = 0.25 * h;
			ode->last_rejected = 1;
			continue;
		}
		err = error_norm(ode);
		fac11 = pow(err, expo1);
		if (err <= 1.0) {
			fac = fac11 / pow(ode->facold, beta);
			fac = fmax(facc2, fmin(facc1, fac / safe));
			hnew = h / fac;
			if (ode->last_rejected)
				hnew = fmin(hnew, h);
			/* A step cut short to land keeps the size the controller allowed before. */
			if (last)
				hnew = fmax(hnew, ode->h);
			ode->facold = fmax(err, 1e-4);
			ode->last_rejected = 0;
			t_new = last ? t_stop : ode->t + h;
			accept(ode, h, t_new);
			ode->h = fmin(hnew, ode->opts.hmax > 0 ? ode->opts.hmax : INFINITY);
			return GB_OK;
		}
		ode->stats.rejected++;
		ode->h = h / fmin(facc1, fac11 / safe);
		ode->last_rejected = 1;
	}
}

static gb_status step_evolve(gb_ode *ode, double t_stop)
{
	double t = ode->t, h = ode->h;
	int rc;

	if (h <= 0) {
		h = ode->opts.h;
		if (h <= 0) {
			rc = initial_step(ode, t_stop - ode->t, &h);
			if (rc != 0)
				return rc < 0 ? GB_EINVAL : GB_ENONFINITE;
		}
	}
	if (ode->opts.hmax > 0)
		h = fmin(h, ode->opts.hmax);
	if (ode->opts.max_steps > 0 &&
	    ode->stats.accepted + ode->stats.rejected >= ode->opts.max_steps)
		return GB_ESTEP;
	memcpy(ode->xtry, ode->x, ode->dim * sizeof *ode->x);
	rc = ode->type->evolve(ode->state, ode->sys, &t, t_stop, ode->xtry, ode->xerr, &h,
			       &ode->stats.nfe, &ode->stats.rejected);
	if (rc < 0)
		return GB_EINVAL;
	if (rc > 0 || !all_finite(ode->xtry, ode->dim))
		return GB_ESTEP;
	if (!(t > ode->t) || t > t_stop)
		return GB_EINTERNAL;
	accept(ode, t - ode->t, t);
	ode->h = h;
	return GB_OK;
}

gb_status gb_ode_step(gb_ode *ode, double t_stop)
{
	if (!(t_stop > ode->t))
		return GB_EINVAL;
	if (ode->type->evolve != NULL)
		return step_evolve(ode, t_stop);
	return ode->type->adaptive ? step_adaptive(ode, t_stop) : step_fixed(ode, t_stop);
}

double gb_ode_t(const gb_ode *ode)
{
	return ode->t;
}

const double *gb_ode_x(const gb_ode *ode)
{
	return ode->x;
}

double gb_ode_t_prev(const gb_ode *ode)
{
	return ode->t_prev;
}

/* Cubic Hermite on the last step: x0 h00 + h f0 h10 + x1 h01 + h f1 h11. */
static void hermite(const gb_ode *ode, double th, double *xout)
{
	double h = ode->t - ode->t_prev, th1 = 1 - th;
	size_t i;

	for (i = 0; i < ode->dim; i++)
		xout[i] = th1 * ode->x_prev[i] + th * ode->x[i] +
			  th * th1 * ((2 * th - 1) * (ode->x[i] - ode->x_prev[i]) +
				      h * (th1 * ode->dxdt_prev[i] - th * ode->dxdt[i]));
}

gb_status gb_ode_dense(gb_ode *ode, double t, double *xout)
{
	double h = ode->t - ode->t_prev, th;

	if (h <= 0 || t >= ode->t) {
		memcpy(xout, ode->x, ode->dim * sizeof *xout);
		return GB_OK;
	}
	th = (t <= ode->t_prev) ? 0 : (t - ode->t_prev) / h;
	if (ode->type->dense == NULL) {
		if (!ode->dxdt_prev_ok || !ode->dxdt_ok) {
			int rc = 0;

			if (!ode->dxdt_prev_ok)
				rc |= ode->sys->f(ode->t_prev, ode->x_prev, ode->dxdt_prev,
						  ode->sys->params);
			if (!ode->dxdt_ok)
				rc |= ode->sys->f(ode->t, ode->x, ode->dxdt, ode->sys->params);
			ode->stats.nfe += (unsigned long)(!ode->dxdt_prev_ok + !ode->dxdt_ok);
			ode->dxdt_prev_ok = ode->dxdt_ok = 1;
			if (rc != 0)
				return GB_ENONFINITE;
		}
		hermite(ode, th, xout);
		return GB_OK;
	}
	if (!ode->dense_ready) {
		int rc = ode->type->prepare_dense(ode->state, ode->sys, ode->t_prev, h, ode->x,
						  ode->dxdt, &ode->stats.nfe);

		if (rc != 0) {
			hermite(ode, th, xout);
			return GB_ENONFINITE;
		}
		ode->dense_ready = 1;
	}
	ode->type->dense(ode->state, th, xout);
	return GB_OK;
}

const gb_ode_stats *gb_ode_get_stats(const gb_ode *ode)
{
	return &ode->stats;
}

int gb_ode_snap_get(const gb_ode *ode, gb_ode_snap *s)
{
	if (!ode->type->restorable || ode->dim > GB_ODE_SNAP_DIM)
		return -1;
	memset(s, 0, sizeof *s);
	s->dim = ode->dim;
	s->t = ode->t;
	s->h = ode->h;
	s->facold = ode->facold;
	s->last_rejected = ode->last_rejected;
	s->seg_t0 = ode->seg_t0;
	s->seg_stop = ode->seg_stop;
	s->seg_n = ode->seg_n;
	s->seg_k = ode->seg_k;
	memcpy(s->x, ode->x, ode->dim * sizeof *s->x);
	memcpy(s->dxdt, ode->dxdt, ode->dim * sizeof *s->dxdt);
	s->stats = ode->stats;
	s->nonstiff = ode->nonstiff;
	return 0;
}

gb_status gb_ode_snap_set(gb_ode *ode, const gb_ode_snap *s)
{
	if (!ode->type->restorable || s->dim != ode->dim || !isfinite(s->t) ||
	    !all_finite(s->x, s->dim) || !all_finite(s->dxdt, s->dim))
		return GB_EINVAL;
	ode->t = ode->t_prev = s->t;
	ode->h = s->h;
	ode->facold = s->facold;
	ode->last_rejected = s->last_rejected;
	ode->seg_t0 = s->seg_t0;
	ode->seg_stop = s->seg_stop;
	ode->seg_n = s->seg_n;
	ode->seg_k = s->seg_k;
	memcpy(ode->x, s->x, ode->dim * sizeof *s->x);
	memcpy(ode->dxdt, s->dxdt, ode->dim * sizeof *s->dxdt);
	memcpy(ode->x_prev, s->x, ode->dim * sizeof *s->x);
	memcpy(ode->dxdt_prev, s->dxdt, ode->dim * sizeof *s->dxdt);
	ode->dxdt_ok = ode->dxdt_prev_ok = 1;
	ode->dense_ready = 1;
	ode->stats = s->stats;
	ode->nonstiff = s->nonstiff;
	return GB_OK;
}
