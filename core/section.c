/*
 * section.c: one trajectory on the stroboscopic section: steps land on every tau = n T,
 * the samples after the transient are kept, the period and winding are read off them.
 */
#include "core/section.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/shooting.h"

typedef struct sec_params {
	const gb_model *model;   /* borrowed */
	const gb_torque *torque; /* borrowed */
	long piece;              /* torque piece */
	gb_forcing forcing;      /* sin(eta tau) of the stages, one sincos a step */
} sec_params;

static int sec_rhs(double t, const double *x, double *dx, void *params)
{
	sec_params *p = params;
	double g = 1.0 + p->model->gamma * gb_forcing_sin(&p->forcing, t);

	gb_model_rhs_g(p->model, g, x, gb_torque_value(p->torque, p->piece, t), dx);
	return 0;
}

/* Taylor coefficients for the taylor method, with the torque's series on its piece. */
static int sec_series(double t, const double *x, int order, double *coef, void *params)
{
	const sec_params *p = params;

	return gb_torque_model_series(p->model, p->torque, p->piece, t, x, order, coef);
}

static double now_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void gb_section_result_clear(gb_section_result *res)
{
	if (res == NULL)
		return;
	free(res->x);
	memset(res, 0, sizeof *res);
}

/* Max-norm distance of two states, beta modulo 2 pi. */
static double sec_dist(const double *a, const double *b)
{
	double d1 = fabs(a[0] - b[0]), d3 = fabs(a[2] - b[2]);
	double d2 = fabs(remainder(a[1] - b[1], 2 * M_PI));

	return fmax(d1, fmax(d2, d3));
}

/* Max distance of the pairs p apart over the whole sample; stops once above stop. */
static double sec_repeat(const double *x, long n, long p, double stop)
{
	double dmax = 0;
	long i;

	for (i = 0; i + p < n && dmax <= stop; i++)
		dmax = fmax(dmax, sec_dist(x + 3 * i, x + 3 * (i + p)));
	return dmax;
}

void gb_section_classify(const double *x, long n, double tol, gb_section_class *c)
{
	double best = INFINITY;
	long p;

	memset(c, 0, sizeof *c);
	c->period_max = (int)(n / 2 < GB_SECTION_PERIOD_MAX ? n / 2 : GB_SECTION_PERIOD_MAX);
	c->reason = c->period_max > 0 ? GB_SECTION_NONE : GB_SECTION_TOO_SHORT;
	/* every p in turn, smallest first: the first that repeats has no divisor that does */
	for (p = 1; p <= c->period_max; p++) {
		/* past both tol and the best so far, the exact maximum is not needed */
		double d = sec_repeat(x, n, p, fmax(tol, best));

		if (d < tol) {
			c->period = (int)p;
			c->best = (int)p;
			c->reason = GB_SECTION_FOUND;
			c->residual = d;
			c->turns = lround((x[3 * p + 1] - x[1]) / (2 * M_PI));
			return;
		}
		if (d < best) {
			best = d;
			c->best = (int)p;
		}
	}
	c->residual = isfinite(best) ? best : 0;
}

int gb_section_period(const double *x, long n, double tol, double *residual)
{
	gb_section_class c;

	gb_section_classify(x, n, tol, &c);
	*residual = c.residual;
	return c.period;
}

const char *gb_section_reason_str(gb_section_reason r)
{
	switch (r) {
	case GB_SECTION_FOUND:
		return "found";
	case GB_SECTION_NONE:
		return "none-up-to-limit";
	case GB_SECTION_TOO_SHORT:
		return "sample-too-short";
	}
	return "unknown";
}

void gb_section_result_finish(gb_section_result *res, double period_tol)
{
	long k = res->n, m;

	res->period_tol = period_tol > 0 ? period_tol : GB_SECTION_TOL_DEFAULT;
	memcpy(res->end, res->x + 3 * (k - 1), 3 * sizeof(double));
	gb_section_classify(res->x, k, res->period_tol, &res->cls);
	res->period = res->cls.period;
	res->residual = res->cls.residual;
	/* over a whole number of periods, or a period-2 orbit's alternation biases it */
	m = res->period > 0 ? (k - 1) / res->period * res->period : k - 1;
	res->winding = m > 0 ? (res->x[3 * m + 1] - res->x[1]) / (2 * M_PI * (double)m) : 0;
}

gb_status gb_section_run(const gb_section_spec *s, gb_progress_fn progress, void *ctx,
			 gb_section_result *res, gb_error *err)
{
	sec_params par = { &s->model, &s->torque, gb_torque_piece(&s->torque, 0.0),
			   { 0, 0, 0, 1, 0 } };
	gb_ode_system sys = { sec_rhs, 3, &par, NULL, sec_series };
	gb_ode *ode = NULL;
	double T, t0 = now_s(), last = t0, t_switch;
	long ntot, n = 1, k = 0;
	unsigned long steps = 0;
	gb_status rc;

	memset(res, 0, sizeof *res);
	gb_forcing_init(&par.forcing, s->model.eta);
	rc = gb_model_check(&s->model, err);
	if (rc == GB_OK)
		rc = gb_model_check_state(&s->model, s->initial, "initial", err);
	if (rc == GB_OK)
		rc = gb_torque_check(&s->torque, err);
	if (rc != GB_OK)
		return rc;
	if (s->transient_periods < 0 || s->sample_periods < 1 || s->method == NULL)
		return gb_error_set(err, GB_EINVAL, "sample_periods",
				    "need transient_periods >= 0, sample_periods >= 1, a method");
	T = gb_model_period(&s->model);
	ntot = s->transient_periods + s->sample_periods - 1;  /* the last section index */
	res->x = malloc(3 * (size_t)s->sample_periods * sizeof *res->x);
	if (res->x == NULL)
		return gb_error_set(err, GB_ENOMEM, "", "out of memory for %ld section points",
				    s->sample_periods);
	ode = gb_ode_new(s->method, &sys, &s->ode, err);
	if (ode == NULL) {
		rc = err ? err->code : GB_ENOMEM;
		goto fail;
	}
	rc = gb_ode_reset(ode, 0.0, s->initial);
	if (rc != GB_OK) {
		gb_error_set(err, rc, "initial", "the right-hand side is not finite at the start");
		goto fail;
	}
	if (s->transient_periods == 0) {
		memcpy(res->x, s->initial, 3 * sizeof(double));
		k = 1;
	}
	t_switch = gb_torque_switch_after(&s->torque, par.piece);
	while (n <= ntot) {
		double t;

		rc = gb_shooting_step(ode, &s->torque, &par.piece, &t_switch, (double)n * T);
		if (rc != GB_OK) {
			gb_error_set(err, rc, "integrator", "integration failed at tau = %.17g: %s",
				     gb_ode_t(ode), gb_status_str(rc));
			goto fail;
		}
		t = gb_ode_t(ode);
		if (t == (double)n * T) {
			if (n >= s->transient_periods)
				memcpy(res->x + 3 * k++, gb_ode_x(ode), 3 * sizeof(double));
			n++;
		}
		if (progress != NULL && ++steps % 64 == 0) {
			double w = now_s();

			if (w - last >= 0.005) {
				last = w;
				if (progress((double)n / (double)(ntot + 1), ctx) != 0) {
					rc = gb_error_set(err, GB_ECANCELED, "", "cancelled");
					goto fail;
				}
			}
		}
	}
	res->n = k;
	gb_section_result_finish(res, s->period_tol);
	res->stats = *gb_ode_get_stats(ode);
	gb_ode_free(ode);
	res->wall_s = now_s() - t0;
	if (k != s->sample_periods)
		return gb_error_set(err, GB_EINTERNAL, "", "sampled %ld of %ld", k,
				    s->sample_periods);
	return GB_OK;
fail:
	gb_ode_free(ode);
	gb_section_result_clear(res);
	return rc;
}
