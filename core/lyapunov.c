/*
 * lyapunov.c: the QR (Benettin) Lyapunov spectrum with block error estimates and the
 * divergence sum rule (lyapunov.h).
 */
#include "core/lyapunov.h"

#include <math.h>
#include <string.h>
#include <time.h>

#include "core/lyapunov_impl.h"
#include "core/model_inline.h"
#include "core/section.h"
#include "core/shooting.h"

#define NY 13   /* state 3, fundamental matrix 9, divergence integral 1 */

/*
 * The fused right-hand side of y = (x, Phi, D): the model's RHS and Jacobian inlined
 * (model_inline.h, one sincos of beta), and Phi' = J Phi with the structure of J: its
 * middle row is (0, 0, 1) exactly (x2' = x3), so that row of Phi' is a copy of Phi's
 * last row, and trace J = J11 + J33. The same numbers as gb_variational's RHS (whose sums
 * start from 0 and add the zero products exactly), with a third of the tangent products
 * and no call per stage. Torque: the value of the current piece (a constant torque
 * value adds no Jacobian terms), as gb_variational does.
 */
typedef struct lya_sys {
	const gb_model *model;    /* borrowed */
	const gb_torque *torque;  /* borrowed */
	long piece;               /* torque piece, maintained at the switches */
	gb_forcing forcing;       /* sin(eta tau) of the stages */
} lya_sys;

/*
 * sin(eta t) as gb_forcing_sin (angle addition from a base while |d| <= 1/8, the same
 * Taylor polynomials of d = eta (t - t0)), with the polynomials' divisions by constants
 * made multiplications by their reciprocals: within an ulp or two of gb_forcing_sin
 * (each reciprocal rounds once), and without the eleven divisions, whose latency was a
 * sixth of the run (perf).
 */
static double lya_forcing_sin(gb_forcing *f, double t)
{
	double d = f->eta * (t - f->t0), d2, sd, cd;

	if (!f->valid || !(fabs(d) <= 0.125)) {
		f->t0 = t;
		f->s0 = sin(f->eta * t);
		f->c0 = cos(f->eta * t);
		f->valid = 1;
		return f->s0;
	}
	d2 = d * d;
	sd = d * (1 - d2 * (1.0 / 6) * (1 - d2 * (1.0 / 20) * (1 - d2 * (1.0 / 42) *
		 (1 - d2 * (1.0 / 72) * (1 - d2 * (1.0 / 110))))));
	cd = 1 - d2 * 0.5 * (1 - d2 * (1.0 / 12) * (1 - d2 * (1.0 / 30) * (1 - d2 * (1.0 / 56) *
		 (1 - d2 * (1.0 / 90) * (1 - d2 * (1.0 / 132))))));
	return f->s0 * cd + f->c0 * sd;
}

static int lya_rhs(double t, const double *y, double *dy, void *params)
{
	lya_sys *v = params;
	double J[9], sf = lya_forcing_sin(&v->forcing, t);
	double m = v->torque->kind != GB_TORQUE_NONE ? gb_torque_value(v->torque, v->piece, t)
						     : 0.0;
	int j;

	gb_model_rhs_jac_inl(v->model, 1.0 + v->model->gamma * sf, sf, y, m, dy, J, NULL);
	for (j = 0; j < 3; j++) {
		dy[3 + j] = J[0] * y[3 + j] + J[1] * y[6 + j] + J[2] * y[9 + j];
		dy[6 + j] = y[9 + j];
		dy[9 + j] = J[6] * y[3 + j] + J[7] * y[6 + j] + J[8] * y[9 + j];
	}
	dy[12] = J[0] + J[8];
	return 0;
}

static double now_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static gb_status check(const gb_lyapunov_spec *s, gb_error *err)
{
	gb_status rc = gb_model_check(&s->model, err);

	if (rc == GB_OK)
		rc = gb_model_check_state(&s->model, s->initial, "initial", err);
	if (rc == GB_OK)
		rc = gb_torque_check(&s->torque, err);
	if (rc != GB_OK)
		return rc;
	if (s->transient_periods < 0)
		return gb_error_set(err, GB_EINVAL, "transient_periods", "must be >= 0");
	if (s->align_periods < 0)
		return gb_error_set(err, GB_EINVAL, "align_periods", "must be >= 0");
	if (s->periods < 1)
		return gb_error_set(err, GB_EINVAL, "periods", "must be >= 1");
	if (!(s->renormalize >= 0) || !isfinite(s->renormalize))
		return gb_error_set(err, GB_EINVAL, "renormalize", "must be >= 0 and finite");
	if (s->blocks < 0 || s->blocks > 1000)
		return gb_error_set(err, GB_EINVAL, "blocks", "must be in [0, 1000]");
	if (s->method == NULL)
		return gb_error_set(err, GB_EINVAL, "integrator/method", "no method");
	return GB_OK;
}

/* Progress of the averaging, after the transient's share. */
typedef struct lya_prog {
	gb_progress_fn fn;
	void *ctx;
	double lo, span;
} lya_prog;

static int lya_progress(double f, void *ctx)
{
	lya_prog *p = ctx;

	return p->fn(p->lo + p->span * f, p->ctx);
}

gb_status gb_lyapunov_run(const gb_lyapunov_spec *s, gb_progress_fn progress, void *ctx,
			  gb_lyapunov_result *res, gb_error *err)
{
	lya_sys var = { &s->model, &s->torque, 0, { 0, 0, 0, 1, 0 } };
	gb_ode_system sys = { lya_rhs, NY, &var, NULL, NULL };
	gb_ode *ode = NULL;
	double T, dt, t0, t_end, y[NY];
	double beta0 = 0, div0 = 0;
	double wall0 = now_s(), last = wall0, t_switch;
	long q, M, MA, j, B;
	double frac_tr;
	gb_lya_acc acc;
	gb_status rc;

	memset(res, 0, sizeof *res);
	rc = check(s, err);
	if (rc != GB_OK)
		return rc;
	T = gb_model_period(&s->model);
	q = s->renormalize > 0 ? lround(fmax(1.0, T / s->renormalize)) : 32;
	dt = T / (double)q;
	M = s->periods * q;
	MA = s->align_periods * q;     /* the alignment's intervals, before the averaging */
	B = s->blocks > 0 ? s->blocks : 10;
	if (B > M)
		B = M;
	gb_lya_acc_init(&acc, M, B, dt);
	frac_tr = (double)s->transient_periods /
		  (double)(s->transient_periods + 4 * (s->align_periods + s->periods));
	/* The transient: the state alone, on the section's steps. */
	if (s->transient_periods > 0) {
		gb_section_spec ss;
		gb_section_result sr;
		lya_prog pt = { progress, ctx, 0, frac_tr };

		memset(&ss, 0, sizeof ss);
		ss.model = s->model;
		memcpy(ss.initial, s->initial, sizeof ss.initial);
		ss.transient_periods = s->transient_periods;
		ss.sample_periods = 1;
		ss.method = s->method;
		ss.ode = s->ode;
		ss.torque = s->torque;
		rc = gb_section_run(&ss, progress ? lya_progress : NULL, &pt, &sr, err);
		if (rc != GB_OK)
			return rc;
		memcpy(y, sr.end, 3 * sizeof(double));
		res->stats = sr.stats;
		gb_section_result_clear(&sr);
	} else {
		memcpy(y, s->initial, 3 * sizeof(double));
	}
	t0 = (double)s->transient_periods * T;
	t_end = (double)(s->transient_periods + s->align_periods + s->periods) * T;
	memset(y + 3, 0, (NY - 3) * sizeof *y);   /* y = (x, I, D = 0) */
	y[3] = y[7] = y[11] = 1;
	var.piece = gb_torque_piece(&s->torque, t0);
	gb_forcing_init(&var.forcing, s->model.eta);
	ode = gb_ode_new(s->method, &sys, &s->ode, err);
	if (ode == NULL)
		return err ? err->code : GB_ENOMEM;
	rc = gb_ode_reset(ode, t0, y);
	if (rc != GB_OK) {
		gb_error_set(err, rc, "initial", "the right-hand side is not finite");
		goto out;
	}
	t_switch = gb_torque_switch_after(&s->torque, var.piece);
	for (j = 1 - MA; j <= M; j++) {
		/* j <= 0: the alignment; stop times as multiples of dt from tau = 0, never sums */
		double t_qr = j == M ? t_end
				     : (double)((s->transient_periods + s->align_periods) * q + j) * dt;
		if (j == 1) {                    /* the averaging starts here */
			beta0 = gb_ode_x(ode)[1];
			div0 = gb_ode_x(ode)[12];
		}

		while (gb_ode_t(ode) < t_qr) {
			/* a switch within rounding of t_qr is taken there */
			rc = gb_shooting_step(ode, &s->torque, &var.piece, &t_switch, t_qr);
			if (rc != GB_OK) {
				gb_error_set(err, rc, "integrator", "integration failed at tau = "
					     "%.17g: %s", gb_ode_t(ode), gb_status_str(rc));
				goto out;
			}
		}
		memcpy(y, gb_ode_x(ode), sizeof y);
		{
			double l[3] = { 0, 0, 0 };

			if (gb_lya_qr(y + 3, l) != 0) {
				rc = gb_error_set(err, GB_ENONFINITE, "integrator",
						  "a tangent vector vanished at tau = %.17g", t_qr);
				goto out;
			}
			gb_lya_acc_add(&acc, j, l);
		}
		rc = gb_ode_set_state(ode, y);
		if (rc != GB_OK)
			goto out;
		if (progress != NULL) {
			double w = now_s();

			if (w - last >= 0.005) {
				last = w;
				if (progress(frac_tr + (1 - frac_tr) * (double)(j + MA) /
					     (double)(M + MA), ctx)) {
					rc = gb_error_set(err, GB_ECANCELED, "", "cancelled");
					goto out;
				}
			}
		}
	}
	{
		double tot = t_end - (t0 + (double)s->align_periods * T);

		gb_lya_acc_result(&acc, tot, res);
		res->divergence = (gb_ode_x(ode)[12] - div0) / tot;
		res->winding = (y[1] - beta0) / (2 * M_PI * (double)s->periods);
		memcpy(res->end, y, 3 * sizeof(double));
	}
	{
		const gb_ode_stats *st = gb_ode_get_stats(ode);

		res->stats.nfe += st->nfe;
		res->stats.accepted += st->accepted;
		res->stats.rejected += st->rejected;
		res->stats.err_sum += st->err_sum;
		res->stats.err_max = fmax(res->stats.err_max, st->err_max);
	}
	rc = GB_OK;
out:
	gb_ode_free(ode);
	res->wall_s = now_s() - wall0;
	return rc;
}
