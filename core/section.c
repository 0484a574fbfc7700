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

#define SEC_SETTLE_W 6          /* least window of the early end, periods */

/* The differences |P_m - P_{m-p}| for m in (lo, hi], their maximum. */
static double sec_window(const double *P, long lo, long hi, long p)
{
	double e = 0;
	long m;

	for (m = lo + 1; m <= hi; m++)
		e = fmax(e, sec_dist(P + 3 * m, P + 3 * (m - p)));
	return e;
}

/*
 * The early end's test at section time n of N (section.h): the first candidate p <= pmax
 * whose bound B is within settle_tol, with its E_b in *eb; 0 when none. P holds P_0..P_n.
 */
static long sec_settled(const double *P, long n, long N, long pmax, double tol,
			double settle_tol, double *eb)
{
	long p;

	for (p = 1; p <= pmax; p++) {
		long W = p > SEC_SETTLE_W ? p : SEC_SETTLE_W, J;
		double ea, b, rho, B;

		if (n - 2 * W - p < 0)
			break;                  /* the larger p need still longer windows */
		if (!(sec_dist(P + 3 * n, P + 3 * (n - p)) < tol))
			continue;
		b = sec_window(P, n - W, n, p);
		ea = sec_window(P, n - 2 * W, n - W, p);
		if (!(b <= ea))
			continue;               /* growing (or not finite) */
		rho = ea > 0 ? pow(b / ea, (double)p / (double)W) : 0;
		J = (N - n + p - 1) / p;
		B = b * fmax(1, rho < 1 ? fmin(rho / (1 - rho), (double)J) : (double)J);
		if (B <= settle_tol) {
			*eb = b;
			return p;
		}
	}
	return 0;
}

/*
 * One run of gb_section_run; settle: whether the transient may end early (section.h),
 * *eb then the E_b it ended on.
 */
static gb_status sec_run(const gb_section_spec *s, int settle, double *eb,
			 gb_progress_fn progress, void *ctx, gb_section_result *res, gb_error *err)
{
	sec_params par = { &s->model, &s->torque, gb_torque_piece(&s->torque, 0.0),
			   { 0, 0, 0, 1, 0 } };
	gb_ode_system sys = { sec_rhs, 3, &par, NULL, sec_series };
	gb_ode *ode = NULL;
	double T, t0 = now_s(), last = t0, t_switch, *P = NULL;
	long ntot, n = 1, k = 0, N = s->transient_periods, pmax, jump_at = -1, sp = 0;
	long first = N;          /* the first sampled section index */
	double x0[3];            /* the start, beta reduced modulo 2 pi (section.h) */
	double shift;            /* added to the sampled betas: the start's whole turns,
				  * and those of N - first once ended early */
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
	memcpy(x0, s->initial, sizeof x0);
	x0[1] = remainder(s->initial[1], 2 * M_PI);
	shift = s->initial[1] - x0[1];
	T = gb_model_period(&s->model);
	ntot = s->transient_periods + s->sample_periods - 1;  /* the last section index */
	pmax = s->sample_periods / 2 < GB_SECTION_PERIOD_MAX ? s->sample_periods / 2
							     : GB_SECTION_PERIOD_MAX;
	settle = settle && s->torque.kind == GB_TORQUE_NONE && pmax > 0 &&
		 N > 2 * SEC_SETTLE_W + 1;
	res->x = malloc(3 * (size_t)s->sample_periods * sizeof *res->x);
	if (settle)
		P = malloc(3 * (size_t)(N + 1) * sizeof *P);
	if (res->x == NULL || (settle && P == NULL)) {
		free(P);
		return gb_error_set(err, GB_ENOMEM, "", "out of memory for %ld section points",
				    s->sample_periods);
	}
	if (settle)
		memcpy(P, x0, 3 * sizeof *P);
	ode = gb_ode_new(s->method, &sys, &s->ode, err);
	if (ode == NULL) {
		rc = err ? err->code : GB_ENOMEM;
		goto fail;
	}
	rc = gb_ode_reset(ode, 0.0, x0);
	if (rc != GB_OK) {
		gb_error_set(err, rc, "initial", "the right-hand side is not finite at the start");
		goto fail;
	}
	if (s->transient_periods == 0) {
		memcpy(res->x, s->initial, 3 * sizeof(double));
		k = 1;
	}
	res->transient_used = N;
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
			if (n >= first) {
				memcpy(res->x + 3 * k, gb_ode_x(ode), 3 * sizeof(double));
				res->x[3 * k++ + 1] += shift;
			}
			if (P != NULL && n < N && jump_at < 0) {
				memcpy(P + 3 * n, gb_ode_x(ode), 3 * sizeof *P);
				sp = sec_settled(P, n, N, pmax, s->period_tol > 0 ? s->period_tol :
						 GB_SECTION_TOL_DEFAULT, s->settle_tol, eb);
				if (sp > 0)
					jump_at = n + (N - n) % sp;
			}
			if (n == jump_at && n < N) {
				/* n is N's phase of the cycle: sample from here, beta wound on */
				double turns = (double)lround((gb_ode_x(ode)[1] -
							       P[3 * (n - sp) + 1]) / (2 * M_PI));

				shift += 2 * M_PI * turns * (double)((N - n) / sp);
				res->transient_used = n;
				res->settle_period = (int)sp;
				first = n;
				ntot = n + s->sample_periods - 1;
				memcpy(res->x, gb_ode_x(ode), 3 * sizeof(double));
				res->x[1] += shift;
				k = 1;
			}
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
	free(P);
	res->wall_s = now_s() - t0;
	if (k != s->sample_periods)
		return gb_error_set(err, GB_EINTERNAL, "", "sampled %ld of %ld", k,
				    s->sample_periods);
	return GB_OK;
fail:
	gb_ode_free(ode);
	free(P);
	gb_section_result_clear(res);
	return rc;
}

/* The early end's check (section.h): a period dividing p, repeating at p within bound. */
static int sec_settle_confirmed(const gb_section_result *r, double eb, double settle_tol)
{
	return r->period > 0 && r->settle_period % r->period == 0 &&
	       sec_repeat(r->x, r->n, r->settle_period, INFINITY) <=
		       fmax(4 * eb, settle_tol);
}

/* Progress of gb_section_run's runs: never below the last fraction passed on (monotone
 * over a run whose check failed and its rerun). */
typedef struct sec_prog {
	gb_progress_fn fn;
	void *ctx;
	double last;
} sec_prog;

static int sec_progress(double f, void *ctx)
{
	sec_prog *r = ctx;

	r->last = fmax(f, r->last);
	return r->fn(r->last, r->ctx);
}

gb_status gb_section_run(const gb_section_spec *s, gb_progress_fn progress, void *ctx,
			 gb_section_result *res, gb_error *err)
{
	gb_section_result full;
	sec_prog rp = { progress, ctx, 0 };
	gb_progress_fn fn = progress != NULL ? sec_progress : NULL;
	double eb = 0;
	gb_status rc = sec_run(s, s->settle_tol > 0, &eb, fn, &rp, res, err);

	if (rc != GB_OK || res->settle_period == 0 ||
	    sec_settle_confirmed(res, eb, s->settle_tol))
		return rc;
	rc = sec_run(s, 0, &eb, fn, &rp, &full, err);
	if (rc != GB_OK) {
		gb_section_result_clear(res);
		return rc;
	}
	full.stats.nfe += res->stats.nfe;          /* both runs' cost */
	full.stats.accepted += res->stats.accepted;
	full.stats.rejected += res->stats.rejected;
	full.stats.err_sum += res->stats.err_sum;
	full.wall_s += res->wall_s;
	full.settle_redone = 1;
	gb_section_result_clear(res);
	*res = full;
	return GB_OK;
}
