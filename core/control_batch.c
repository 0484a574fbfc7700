/*
 * control_batch.c: the rows of an open-loop control scan (constant torque, periodic
 * torque, dither as a torque or inside the nonlinearity) in lockstep, as the lanes of
 * one batched tangent run (batch_tangent.h): control.h's gb_control_batch_run.
 *
 * An open-loop strategy is a torque on the model (torque.h), or the dither inside the
 * gravity term (the batched run's gb_batch_dither: sin(beta + d) = s cos d + c sin d,
 * the wave's switches the lane's stops, d = 0 until t_on as in gb_control_run), so a
 * row is a Lyapunov run with that torque or dither: the state alone until t_on (the
 * transient), the tangent from t_on on, renormalised every T / q_r as the scalar
 * control run does, the first periods - exponent_periods controlled periods not
 * averaged (the alignment), the last exponent_periods averaged into the same blocks.
 * The section points are the lanes' states at every tau = k T
 * (gb_batch_lyapunov_run_sec), and the settle test the scalar run's (control_impl.h).
 * The effort of a torque is known in closed form, so it is exact here where the
 * scalar run integrates u^2 to its tolerance and takes max |u| over its step ends: a
 * constant m gives RMS = max = |m| in every controlled period, a square wave RMS =
 * max = amplitude (the dither inside too: its u is d, as the scalar run reports it;
 * averaged, u = 0), a periodic torque A sin(w tau + p) over [a, b]
 * RMS^2 = A^2 [1/2 - (sin 2(w b + p) - sin 2(w a + p)) / (4 w (b - a))] and max |u| the
 * largest |A sin| on [a, b] (A where a crest lies inside, else at an end).
 *
 * What differs from the scalar run: the tangent is the full frame (three vectors,
 * Gram-Schmidt) where the scalar run carries one vector; the largest exponent is the
 * same quantity and agrees within the statistical errors on chaos, to the
 * integration error on a periodic orbit; the steps are the batch's (the stops: QR
 * times, section times, the torque's switches), so section points agree to the
 * integrator's tolerance while the trajectory is not chaotic.
 */
#include "core/control.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/batch_tangent.h"
#include "core/control_impl.h"

/* The row's Lyapunov spec (the lanes' specs differ in the torque only). */
static void cb_lyapunov_spec(const gb_control_spec *s, gb_lyapunov_spec *ls)
{
	const gb_control_strategy *st = &s->strategy;
	double T = gb_model_period(&s->model);
	long n_on = lround(st->t_on / T), q_r, E;

	q_r = s->renormalize > 0 ? lround(fmax(1.0, T / s->renormalize)) : 16;
	E = s->exponent_periods > 0 ? s->exponent_periods
				    : (s->periods / 2 > 0 ? s->periods / 2 : 1);
	memset(ls, 0, sizeof *ls);
	ls->model = s->model;
	memcpy(ls->initial, s->initial, sizeof ls->initial);
	ls->transient_periods = n_on;
	ls->align_periods = s->periods - E;
	ls->periods = E;
	ls->renormalize = T / (double)q_r;
	ls->blocks = s->blocks > 0 ? s->blocks : 10;
	ls->method = s->method;
	ls->ode = s->ode;
	ls->torque.t_on = (double)n_on * T;
	switch (st->kind) {
	case GB_CONTROL_CONSTANT_TORQUE:
		ls->torque.kind = GB_TORQUE_CONSTANT;
		ls->torque.amplitude = st->value;
		break;
	case GB_CONTROL_PERIODIC_TORQUE:
		ls->torque.kind = GB_TORQUE_PERIODIC;
		ls->torque.amplitude = st->amplitude;
		ls->torque.omega = st->omega;
		ls->torque.phase = st->phase;
		break;
	default:   /* dither as a torque; averaged: its mean, none; inside: cb_dither's */
		if (st->averaged || st->where == GB_DITHER_NONLINEARITY) {
			ls->torque.kind = GB_TORQUE_NONE;
			ls->torque.t_on = 0;
		} else {
			ls->torque.kind = GB_TORQUE_SQUARE;
			ls->torque.amplitude = st->amplitude;
			ls->torque.frequency = st->frequency;
		}
		break;
	}
}

/* Dither inside: the row's wave from t_on (the tangent's start), gb_control_run's. */
static int cb_inside(const gb_control_spec *s)
{
	return s->strategy.kind == GB_CONTROL_DITHER &&
	       s->strategy.where == GB_DITHER_NONLINEARITY;
}

static void cb_dither(const gb_control_spec *s, gb_batch_dither *d)
{
	d->amplitude = s->strategy.amplitude;
	d->frequency = s->strategy.frequency;
	d->averaged = s->strategy.averaged;
}

int gb_control_batch_supported(const gb_control_spec *s)
{
	const gb_control_strategy *st = &s->strategy;
	gb_lyapunov_spec ls;
	int open = st->kind == GB_CONTROL_CONSTANT_TORQUE ||
		   st->kind == GB_CONTROL_PERIODIC_TORQUE || st->kind == GB_CONTROL_DITHER;

	/* a lane has one torque, the strategy's: a model torque beside it runs scalar */
	if (!open || !s->exponent || s->exp_method != GB_CONTROL_EXP_TANGENT ||
	    s->max_points != 0 || s->torque.kind != GB_TORQUE_NONE)
		return 0;
	cb_lyapunov_spec(s, &ls);
	return gb_batch_lyapunov_supported(&ls);
}

/* RMS and max of |u| over [a, b] (u the strategy's torque, on). */
static void cb_effort(const gb_control_strategy *st, double a, double b, double *rms,
		      double *mx)
{
	double A = fabs(st->amplitude), w = st->omega, pa, pb, m;

	switch (st->kind) {
	case GB_CONTROL_CONSTANT_TORQUE:
		*rms = *mx = fabs(st->value);
		return;
	case GB_CONTROL_PERIODIC_TORQUE:
		pa = w * a + st->phase;
		pb = w * b + st->phase;
		m = 0.5 - (sin(2 * pb) - sin(2 * pa)) / (4 * w * (b - a));
		*rms = A * sqrt(fmax(0, m));
		/* a crest pi/2 + k pi inside [pa, pb]? */
		if (ceil((pa - M_PI / 2) / M_PI) <= floor((pb - M_PI / 2) / M_PI))
			*mx = A;
		else
			*mx = A * fmax(fabs(sin(pa)), fabs(sin(pb)));
		return;
	default:
		*rms = *mx = st->averaged ? 0 : A;
		return;
	}
}

/*
 * The square wave's switches in (t_on, t_end], as gb_control_run steps onto them (one
 * within 64 ulps after t_end is at t_end, control.c's at()); the product 2 F (b - a)
 * alone may fall an ulp short of a whole count.
 */
static unsigned long cb_switches(const gb_control_strategy *st, double t_on, double t_end)
{
	gb_torque sq = { .kind = GB_TORQUE_SQUARE, .amplitude = st->amplitude,
			 .frequency = st->frequency, .t_on = t_on };
	double lim = t_end + 64 * DBL_EPSILON * fabs(t_end);
	long n = (long)floor(2 * st->frequency * (t_end - t_on));

	/* n switches: the n-th starts piece n, gb_torque_switch_after(n - 1) */
	while (gb_torque_switch_after(&sq, n) <= lim)
		n++;
	while (n > 0 && gb_torque_switch_after(&sq, n - 1) > lim)
		n--;
	return n > 0 ? (unsigned long)n : 0;
}

/* Lane l's control result from its Lyapunov result and its section points. */
static gb_status cb_fill(const gb_control_spec *s, const gb_lyapunov_spec *ls,
			 const gb_lyapunov_result *lr, const double *sec, gb_control_result *res)
{
	const gb_control_strategy *st = &s->strategy;
	double T = gb_model_period(&s->model);
	long n_on = lround(st->t_on / T), np = s->periods, L, k;
	double t_on = (double)n_on * T, ss = 0, mx = 0;
	size_t i;

	memset(res, 0, sizeof *res);
	res->n_section = (size_t)(n_on + np - s->transient_periods + 1);
	res->section_t = malloc(res->n_section * sizeof(double));
	res->section_x = malloc(3 * res->n_section * sizeof(double));
	res->effort_rms = calloc((size_t)np, sizeof(double));
	res->effort_max = calloc((size_t)np, sizeof(double));
	if (res->section_t == NULL || res->section_x == NULL || res->effort_rms == NULL ||
	    res->effort_max == NULL) {
		gb_control_result_clear(res);
		return GB_ENOMEM;
	}
	for (i = 0; i < res->n_section; i++)
		res->section_t[i] = (double)((long)i + s->transient_periods) * T;
	memcpy(res->section_x, sec + 3 * s->transient_periods, 3 * res->n_section *
	       sizeof(double));
	res->n_periods = np;
	for (k = 0; k < np; k++)
		cb_effort(st, t_on + (double)k * T, t_on + (double)(k + 1) * T,
			  &res->effort_rms[k], &res->effort_max[k]);
	L = s->last_periods > 0 ? s->last_periods : (np / 4 > 0 ? np / 4 : 1);
	for (k = np - L; k < np; k++) {
		ss += res->effort_rms[k] * res->effort_rms[k];
		mx = fmax(mx, res->effort_max[k]);
	}
	res->effort_rms_last = sqrt(ss / (double)L);
	res->effort_max_last = mx;
	res->last_periods = L;
	gb_control_settle(s, res, n_on - s->transient_periods >= 0
			  ? n_on - s->transient_periods : 0);
	res->has_exponent = 1;
	res->exponent = lr->exponents[0];
	res->exponent_error = lr->error[0];
	res->exponent_bias = lr->bias[0];
	res->renormalize = ls->renormalize;
	res->renormalizations = (unsigned long)lround((double)np * T / ls->renormalize);
	if (st->kind == GB_CONTROL_DITHER && !st->averaged)
		res->stops_switch = cb_switches(st, t_on, (double)(n_on + np) * T);
	memcpy(res->end, lr->end, sizeof res->end);
	res->stats = lr->stats;
	res->wall_s = lr->wall_s;
	return GB_OK;
}

gb_status gb_control_batch_run(const gb_control_spec *specs, size_t L, gb_batch_isa isa,
			       gb_progress_fn progress, void *ctx, gb_control_result *res,
			       gb_batch_isa *used, gb_error *err)
{
	gb_lyapunov_spec *ls = NULL;
	gb_lyapunov_result *lr = NULL;
	gb_batch_dither *dq = NULL;
	double *sec = NULL;
	size_t l, np = 0;
	gb_status rc = GB_OK;

	if (L == 0 || specs == NULL || res == NULL)
		return gb_error_set(err, GB_EINVAL, "lanes", "need at least one lane");
	memset(res, 0, L * sizeof *res);
	for (l = 0; l < L && rc == GB_OK; l++) {
		rc = gb_control_check(&specs[l], err);
		if (rc == GB_OK && !gb_control_batch_supported(&specs[l]))
			rc = gb_error_set(err, GB_EINVAL, "strategy", "the batched rows need an "
					  "open-loop strategy with the tangent exponent, no time "
					  "history, no model torque, dop853 with rtol and atol only");
		if (rc == GB_OK && (specs[l].strategy.kind != specs[0].strategy.kind ||
				    cb_inside(&specs[l]) != cb_inside(&specs[0])))
			rc = gb_error_set(err, GB_EINVAL, "strategy", "the batched rows need one "
					  "strategy (and one dither's where)");
	}
	if (rc != GB_OK)
		return rc;
	if (isa == GB_BATCH_AUTO)
		isa = gb_batch_isa_supported(GB_BATCH_AVX512) ? GB_BATCH_AVX512
		      : gb_batch_isa_supported(GB_BATCH_AVX2) ? GB_BATCH_AVX2 : GB_BATCH_BASELINE;
	if (used != NULL)
		*used = isa;
	ls = malloc(L * sizeof *ls);
	lr = malloc(L * sizeof *lr);
	if (ls != NULL)
		for (l = 0; l < L; l++)
			cb_lyapunov_spec(&specs[l], &ls[l]);
	if (ls != NULL)
		np = (size_t)(ls[0].transient_periods + ls[0].align_periods + ls[0].periods) + 1;
	if (ls != NULL && np <= ((size_t)-1 / 24) / L)
		sec = malloc(3 * np * L * sizeof(double));
	if (cb_inside(&specs[0])) {
		dq = malloc(L * sizeof *dq);
		for (l = 0; dq != NULL && l < L; l++)
			cb_dither(&specs[l], &dq[l]);
	}
	if (ls == NULL || lr == NULL || sec == NULL || (cb_inside(&specs[0]) && dq == NULL)) {
		rc = gb_error_set(err, GB_ENOMEM, "", "out of memory for the batched rows");
		goto out;
	}
	rc = gb_batch_lyapunov_run_sec(ls, L, isa, progress, ctx, lr, sec, dq, err);
	for (l = 0; l < L && rc == GB_OK; l++)
		if (cb_fill(&specs[l], &ls[l], &lr[l], sec + 3 * np * l, &res[l]) != GB_OK)
			rc = gb_error_set(err, GB_ENOMEM, "", "out of memory for the batched "
					  "rows");
	if (rc != GB_OK)
		for (l = 0; l < L; l++)
			gb_control_result_clear(&res[l]);
out:
	free(ls);
	free(lr);
	free(dq);
	free(sec);
	return rc;
}
