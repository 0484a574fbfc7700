/*
 * section.c: one trajectory on the stroboscopic section: steps land on every tau = n T,
 * the samples after the transient are kept, the period and winding are read off them.
 */
#include "core/section.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <gsl/gsl_complex_math.h>
#include <gsl/gsl_eigen.h>
#include <gsl/gsl_matrix.h>

#include "core/floquet.h"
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
#define SEC_LIN_RTOL 1e-9       /* rtol of the Jacobians of the linear test */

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
 * The linear test of the early end (section.h). A holds the one-period Jacobians A_1 ..
 * A_p (row-major) from P_{n-p}, .., P_{n-1} along the run, M = A_p .. A_1 their
 * product (the p-period map's Jacobian, phase n mod p); mu its spectral radius.
 */
typedef struct sec_lin {
	long p;                          /* the cycle length tested (0: none yet) */
	long at;                         /* the next section time to test (N's phase) */
	int ready;                       /* 1: A, M, mu computed */
	int refused;                     /* 1: no early end for this run (mu too near 1,
					  * or the Jacobians failed) */
	double A[GB_SECTION_PERIOD_MAX][9]; /* one-period Jacobians of the cycle */
	double M[9];                     /* their product */
	double mu;                       /* max |eigenvalue| of M */
} sec_lin;

/* c = a b, 3x3 row-major (c may not alias). */
static void sec_mul3(const double *a, const double *b, double *c)
{
	int i, j;

	for (i = 0; i < 3; i++)
		for (j = 0; j < 3; j++)
			c[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] +
				       a[3 * i + 2] * b[6 + j];
}

/* y = a x, 3x3 row-major. */
static void sec_mulv(const double *a, const double *x, double *y)
{
	int i;

	for (i = 0; i < 3; i++)
		y[i] = a[3 * i] * x[0] + a[3 * i + 1] * x[1] + a[3 * i + 2] * x[2];
}

/* Solve (M - I) z = e by the adjugate; 0 when singular (or not finite). */
static int sec_solve(const double *M, const double *e, double *z)
{
	double a[9], c[9], det;
	int i;

	memcpy(a, M, sizeof a);
	a[0] -= 1;
	a[4] -= 1;
	a[8] -= 1;
	c[0] = a[4] * a[8] - a[5] * a[7];
	c[1] = a[2] * a[7] - a[1] * a[8];
	c[2] = a[1] * a[5] - a[2] * a[4];
	c[3] = a[5] * a[6] - a[3] * a[8];
	c[4] = a[0] * a[8] - a[2] * a[6];
	c[5] = a[2] * a[3] - a[0] * a[5];
	c[6] = a[3] * a[7] - a[4] * a[6];
	c[7] = a[1] * a[6] - a[0] * a[7];
	c[8] = a[0] * a[4] - a[1] * a[3];
	det = a[0] * c[0] + a[1] * c[3] + a[2] * c[6];
	if (!(fabs(det) > 0) || !isfinite(det))
		return 0;
	sec_mulv(c, e, z);
	for (i = 0; i < 3; i++)
		z[i] /= det;
	return isfinite(z[0]) && isfinite(z[1]) && isfinite(z[2]);
}

/* The spectral radius of a 3x3 matrix (GSL); -1 when the solver fails. */
static double sec_radius(const double *M)
{
	double a[9], r = -1;
	gsl_eigen_nonsymm_workspace *w = gsl_eigen_nonsymm_alloc(3);
	gsl_vector_complex *ev = gsl_vector_complex_alloc(3);
	gsl_matrix_view A = gsl_matrix_view_array(a, 3, 3);
	size_t i;

	memcpy(a, M, sizeof a);
	if (w != NULL && ev != NULL && gsl_eigen_nonsymm(&A.matrix, ev, w) == 0)
		for (i = 0, r = 0; i < 3; i++)
			r = fmax(r, gsl_complex_abs(gsl_vector_complex_get(ev, i)));
	gsl_vector_complex_free(ev);
	gsl_eigen_nonsymm_free(w);
	return r;
}

/*
 * The one-period Jacobians of the cycle ending at P_n (lin->p of them, each from a stored
 * section point of the run, dop853 at SEC_LIN_RTOL on the variational system), their
 * product and its spectral radius; lin->refused when any fails or mu >= GB_SECTION_SETTLE_MU.
 * Cost added to *st. Returns GB_ECANCELED when progress asks to stop (checked between the
 * periods), else GB_OK.
 */
static gb_status sec_lin_prepare(const gb_section_spec *s, const double *P, long n, double T,
				 sec_lin *lin, gb_ode_stats *st, gb_progress_fn progress,
				 void *ctx, double frac)
{
	gb_ode_opts o = { SEC_LIN_RTOL, SEC_LIN_RTOL / 100, 0, 0, 0 };
	double M[9], t[9];
	long i;

	memcpy(M, (const double[9]){ 1, 0, 0, 0, 1, 0, 0, 0, 1 }, sizeof M);
	for (i = 0; i < lin->p; i++) {
		gb_floquet_result fr;

		if (gb_floquet_run(&s->model, NULL, P + 3 * (n - lin->p + i), 0.0, T,
				   &gb_stepper_dop853, &o, &fr, NULL) != GB_OK) {
			lin->refused = 1;
			return GB_OK;
		}
		st->nfe += fr.stats.nfe;
		st->accepted += fr.stats.accepted;
		st->rejected += fr.stats.rejected;
		memcpy(lin->A[i], fr.monodromy, sizeof lin->A[i]);
		sec_mul3(fr.monodromy, M, t);
		memcpy(M, t, sizeof M);
		if (progress != NULL && progress(frac, ctx) != 0)
			return GB_ECANCELED;
	}
	memcpy(lin->M, M, sizeof M);
	lin->mu = sec_radius(M);
	lin->ready = 1;
	lin->refused = !(lin->mu >= 0 && lin->mu < GB_SECTION_SETTLE_MU);
	return GB_OK;
}

/*
 * The linear bound at P_n (section.h): delta_0 = P_n - x* = e + (M - I)^-1 e, e = P_n -
 * P_{n-p} (beta modulo 2 pi), carried on by the one-period Jacobians over `periods`
 * section times (the sample's); the largest max-norm of delta_j. INFINITY when M - I is
 * singular.
 */
static double sec_lin_bound(const sec_lin *lin, const double *P, long n, long periods)
{
	double e[3], z[3], d[3], y[3], b = 0;
	long j;

	e[0] = P[3 * n] - P[3 * (n - lin->p)];
	e[1] = remainder(P[3 * n + 1] - P[3 * (n - lin->p) + 1], 2 * M_PI);
	e[2] = P[3 * n + 2] - P[3 * (n - lin->p) + 2];
	if (!sec_solve(lin->M, e, z))
		return INFINITY;
	for (j = 0; j < 3; j++)
		d[j] = e[j] + z[j];
	for (j = 0; j < periods; j++) {
		b = fmax(b, fmax(fabs(d[0]), fmax(fabs(d[1]), fabs(d[2]))));
		sec_mulv(lin->A[j % lin->p], d, y);
		memcpy(d, y, sizeof d);
	}
	return isfinite(b) ? b : INFINITY;
}

/*
 * The early end's test at section time n of N (section.h): the window rule (sec_settled)
 * proposes a cycle length p, to be tested at N's phase; there the linear test decides.
 * *sp = p when the transient may end at n, else 0. GB_ECANCELED from the progress
 * function, else GB_OK.
 */
static gb_status sec_early(const gb_section_spec *s, const double *P, long n, long N,
			   long pmax, double T, sec_lin *lin, double *eb, gb_ode_stats *st,
			   gb_progress_fn progress, void *ctx, double frac, long *sp)
{
	double tol = s->period_tol > 0 ? s->period_tol : GB_SECTION_TOL_DEFAULT;
	gb_status rc;

	*sp = 0;
	if (lin->p == 0) {
		long p = sec_settled(P, n, N, pmax, tol, s->settle_tol, eb);

		if (p == 0)
			return GB_OK;
		lin->p = p;
		lin->at = n + (N - n) % p;
	}
	if (n != lin->at)
		return GB_OK;
	lin->at += lin->p;
	if (!lin->ready) {
		rc = sec_lin_prepare(s, P, n, T, lin, st, progress, ctx, frac);
		if (rc != GB_OK || lin->refused)
			return rc;
	}
	if (!(sec_dist(P + 3 * n, P + 3 * (n - lin->p)) < tol) ||
	    !(sec_lin_bound(lin, P, n, s->sample_periods) <= s->settle_tol))
		return GB_OK;
	*eb = sec_window(P, n - lin->p, n, lin->p);
	*sp = lin->p;
	return GB_OK;
}

/*
 * One run of gb_section_run; settle: whether the transient may end early (section.h),
 * *eb then the E_b it ended on.
 */
static gb_status sec_run(const gb_section_spec *s, int settle, double *eb, sec_lin *lin,
			 gb_progress_fn progress, void *ctx, gb_section_result *res, gb_error *err)
{
	gb_ode_stats lstats;     /* the linear test's Jacobians */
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
	memset(&lstats, 0, sizeof lstats);
	memset(lin, 0, sizeof *lin);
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
			if (P != NULL && n < N && jump_at < 0 && !lin->refused) {
				memcpy(P + 3 * n, gb_ode_x(ode), 3 * sizeof *P);
				rc = sec_early(s, P, n, N, pmax, T, lin, eb, &lstats, progress,
					       ctx, (double)n / (double)(ntot + 1), &sp);
				if (rc != GB_OK) {
					gb_error_set(err, rc, "", "cancelled");
					goto fail;
				}
				if (sp > 0)
					jump_at = n;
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
	res->stats.nfe += lstats.nfe;
	res->stats.accepted += lstats.accepted;
	res->stats.rejected += lstats.rejected;
	res->settle_mu = lin->ready ? lin->mu : -1;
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
	sec_lin *lin = malloc(sizeof *lin);
	gb_status rc;

	if (lin == NULL)
		return gb_error_set(err, GB_ENOMEM, "", "out of memory");
	rc = sec_run(s, s->settle_tol > 0, &eb, lin, fn, &rp, res, err);
	if (rc != GB_OK || res->settle_period == 0 ||
	    sec_settle_confirmed(res, eb, s->settle_tol)) {
		free(lin);
		return rc;
	}
	rc = sec_run(s, 0, &eb, lin, fn, &rp, &full, err);
	free(lin);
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
