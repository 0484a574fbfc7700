/*
 * control.c: one controlled run (control.h says what each strategy is).
 *
 * The integrated state z = (x[3], mu (adaptive only), I, h (the continuous adaptive law
 * only), w): w the tangent (or, TWO_TRAJ, the difference of the second trajectory) of
 * (x, mu, I, h), zero until t_on (the effort's
 * integral of u^2 is a quadrature on the dense output, track_step). The delay systems
 * keep all of z in one history, so the delayed tangent comes from the same steps as the
 * delayed state.
 *
 * What varies along the run is kept in the context and changed only by the loop at a
 * stop (never from inside the RHS, which may not see a stop time exactly): the
 * control is on (t_on passed), the dither's piece, the relay's mode, the number of
 * delay stops passed (the terms of the ETDAS sum that are on), the tangent's scale
 * epochs. Each is a piecewise-constant function of time whose jumps are steps' ends.
 *
 * Tangent scale epochs: a renormalisation at r_j divides w by nu_j and adds log nu_j to
 * L; the history keeps w in the units of the epoch it was stored in, so w(s) in present
 * units is the stored value times exp(L(s) - L_now), L(s) the sum at the last r_j <= s.
 */
#include "core/control.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/control_impl.h"
#include "core/history.h"
#include "core/lyapunov_impl.h"
#include "core/model_inline.h"
#include "core/torque.h"

#define SEG_POINTS 8          /* points of the segment norm */
#define BISECT_MAX 60         /* relay switch location */
#define SCAN_POINTS 4         /* points of a step scanned for a relay switch */
#define GOLDEN_STEPS 20       /* golden-section steps about its peak (0.618^20 = 7e-5) */

typedef struct ctl {
	const gb_control_spec *s;   /* the spec */
	const gb_control_strategy *st;
	gb_model m;                 /* the model, mu written into it for adaptive */
	double T;                   /* forcing period */
	double mu0;                 /* adaptive: mu at tau = 0 */
	int nx;                     /* 3, 4 with mu, 6 with mu, I, h */
	int hold;                   /* the continuous adaptive law: I' = y over the period,
				     * h = I / T held from each section time to the next */
	int iw;                     /* index of w (n when no tangent) */
	int n;                      /* dimension of z */
	int has_w;                  /* the tangent is integrated */
	int delay;                  /* a delay system */
	gb_history *hist;           /* delay systems: all of z */
	gb_forcing forcing;         /* sin(eta tau) */
	int on;                     /* t_on passed */
	int w_on;                   /* the tangent runs */
	long piece;                 /* dither: the square wave's piece */
	gb_torque sq;               /* dither: the square wave */
	long tq_piece;              /* the model's torque (spec torque): its piece */
	int mode;                   /* bang-bang: -1, 0, +1 (e' = K mode while on) */
	int mode2;                  /* bang-bang, TWO_TRAJ: the second trajectory's mode */
	double *sw_t;               /* bang-bang: the relay's switch times, ascending */
	long sw_n, sw_cap;          /* switches logged, room */
	long sw_p[GB_CONTROL_RELAY_DEPTH + 1]; /* per lag k: the first logged switch whose
					 * echo sw_t + k tau_d is still ahead */
	long nterms_on;             /* delayed feedback: terms of the sum that are on */
	long nterms;                /* its cap */
	double *ep_t, *ep_L;        /* scale epochs: start times and sums of logs */
	long ep_n, ep_cap;          /* epochs stored, room */
	double L_now;               /* the present sum */
	int hist_bad;               /* a history evaluation failed */
} ctl;

static double now_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

double gb_control_g_eval(gb_control_g G, double s)
{
	switch (G) {
	case GB_CONTROL_G_LINEAR:
		return s;
	case GB_CONTROL_G_SQUARE:
		return s * fabs(s);
	case GB_CONTROL_G_SQRT:
		return s < 0 ? -sqrt(-s) : sqrt(s);
	case GB_CONTROL_G_SIN:
		return sin(s);
	case GB_CONTROL_G_LOGISTIC:
		return s * (1 - s);
	}
	return s;
}

/* G'(s); the square root's infinite slope at 0 capped at 1e8. */
static double g_deriv(gb_control_g G, double s)
{
	switch (G) {
	case GB_CONTROL_G_LINEAR:
		return 1;
	case GB_CONTROL_G_SQUARE:
		return 2 * fabs(s);
	case GB_CONTROL_G_SQRT:
		return fabs(s) > 2.5e-17 ? 0.5 / sqrt(fabs(s)) : 1e8;
	case GB_CONTROL_G_SIN:
		return cos(s);
	case GB_CONTROL_G_LOGISTIC:
		return 1 - 2 * s;
	}
	return 1;
}

static double *param_field(gb_model *m, gb_control_param p)
{
	return p == GB_CONTROL_PARAM_GAMMA ? &m->gamma : p == GB_CONTROL_PARAM_K1 ? &m->k1
										: &m->k2;
}

/* ---- the field of the controlled model ---- */

/*
 * Inputs of the field beside x: the torque m, the dither inside the nonlinearity as
 * (cos d, sin d) (averaged: (cos A, 0); none: (1, 0)), the control signal uc on the
 * channel.
 */
typedef struct field_in {
	double g, sf;        /* gravity factor 1 + gamma sin(eta tau), sin(eta tau) */
	double mt;           /* torque m of the strategy (its control signal) */
	double mq;           /* the model's open-loop torque m (spec torque) */
	double cd, sd;       /* dither in sin(beta + d) */
	double uc;           /* control signal on the channel */
} field_in;

/*
 * f(x) (dx), and when jac != NULL its Jacobian in x, df/dmu (dmu, adaptive) and df/du
 * (du): MODEL.md's equations with sin beta -> sin(beta + d) and the channel's term.
 */
static void field(const ctl *c, const double x[3], const field_in *in, double dx[3],
		  double jac[9], double dmu[3], double du[3])
{
	const gb_model *m = &c->m;
	gb_control_channel ch = c->st->channel;
	int fb = c->st->kind == GB_CONTROL_DELAYED_FEEDBACK || c->st->kind == GB_CONTROL_BANG_BANG;
	gb_beta_fns b;
	double x1 = x[0], x3 = x[2], rA, u, v, f1, f3, se, ce;
	double ua = 0, vb = 0;

	gb_model_beta_fns_inl(m, x[1], &b);
	se = in->cd * b.s + in->sd * b.c;     /* sin(beta + d) */
	ce = in->cd * b.c - in->sd * b.s;     /* its beta derivative */
	if (fb && ch == GB_CONTROL_CHANNEL_ALPHA)
		ua = m->J11;
	if (fb && ch == GB_CONTROL_CHANNEL_BETA)
		vb = m->J11;
	rA = 1.0 / b.A;
	u = -b.Z * x1 * x3 + b.J * x3 * x3 - m->k1 * x1 + ua * in->uc;
	v = 0.5 * b.Z * x1 * x1 + m->J11 * (in->g * se - in->mt - in->mq) - m->k2 * x3 + vb * in->uc;
	f1 = (m->J11 * u + b.B * v) * rA;
	f3 = (b.K * v + b.B * u) * rA;
	dx[0] = f1;
	dx[1] = x3;
	dx[2] = f3;
	if (fb && ch == GB_CONTROL_CHANNEL_X1)
		dx[0] += in->uc;
	if (fb && ch == GB_CONTROL_CHANNEL_X3)
		dx[2] += in->uc;
	if (jac == NULL)
		return;
	{
		double u1 = -b.Z * x3 - m->k1, u2 = -b.dZ * x1 * x3 - b.B * x3 * x3;
		double u3 = -b.Z * x1 + 2 * b.J * x3;
		double v1 = b.Z * x1, v2 = 0.5 * b.dZ * x1 * x1 + m->J11 * in->g * ce;
		double v3 = -m->k2;

		/* f1, f3 here are those of the model part (the direct channels add
		 * constants in x): the quotient rule's -f dA uses (J11 u + B v) / A */
		f1 = (m->J11 * u + b.B * v) * rA;
		f3 = (b.K * v + b.B * u) * rA;
		jac[0] = (m->J11 * u1 + b.B * v1) * rA;
		jac[1] = (m->J11 * u2 + b.J * v + b.B * v2 - f1 * b.dA) * rA;
		jac[2] = (m->J11 * u3 + b.B * v3) * rA;
		jac[3] = 0;
		jac[4] = 0;
		jac[5] = 1;
		jac[6] = (b.K * v1 + b.B * u1) * rA;
		jac[7] = (b.Z * v + b.K * v2 + b.J * u + b.B * u2 - f3 * b.dA) * rA;
		jac[8] = (b.K * v3 + b.B * u3) * rA;
	}
	if (dmu != NULL) {
		double dua = 0, dvb = 0;

		switch (c->st->parameter) {
		case GB_CONTROL_PARAM_GAMMA:
			dvb = m->J11 * in->sf * se;
			break;
		case GB_CONTROL_PARAM_K1:
			dua = -x1;
			break;
		case GB_CONTROL_PARAM_K2:
			dvb = -x3;
			break;
		}
		dmu[0] = (m->J11 * dua + b.B * dvb) * rA;
		dmu[1] = 0;
		dmu[2] = (b.K * dvb + b.B * dua) * rA;
	}
	if (du != NULL) {
		du[0] = (m->J11 * ua + b.B * vb) * rA + (ch == GB_CONTROL_CHANNEL_X1 && fb);
		du[1] = 0;
		du[2] = (b.K * vb + b.B * ua) * rA + (ch == GB_CONTROL_CHANNEL_X3 && fb);
	}
}

/* The model's torque at t on the piece the loop keeps (tq_piece). */
static double model_torque(const ctl *c, double t)
{
	return c->s->torque.kind == GB_TORQUE_NONE || c->tq_piece < 0 ? 0
		: gb_torque_value(&c->s->torque, c->tq_piece, t);
}

/* The open-loop inputs at t: torque and dither (the loop keeps on and piece). */
static void open_inputs(const ctl *c, double t, field_in *in)
{
	const gb_control_strategy *st = c->st;

	in->mt = 0;
	in->mq = model_torque(c, t);
	in->cd = 1;
	in->sd = 0;
	in->uc = 0;
	if (!c->on)
		return;
	switch (st->kind) {
	case GB_CONTROL_CONSTANT_TORQUE:
		in->mt = st->value;
		break;
	case GB_CONTROL_PERIODIC_TORQUE:
		in->mt = st->amplitude * sin(st->omega * t + st->phase);
		break;
	case GB_CONTROL_DITHER: {
		double d = gb_torque_value(&c->sq, c->piece, t);

		if (st->where == GB_DITHER_TORQUE) {
			in->mt = st->averaged ? 0 : d;
		} else if (st->averaged) {
			in->cd = cos(st->amplitude);
		} else {
			in->cd = cos(d);
			in->sd = sin(d);
		}
		break;
	}
	default:
		break;
	}
}

/* ---- the history and the tangent's epochs ---- */

static double epoch_L(const ctl *c, double s)
{
	long lo = 0, hi = c->ep_n - 1;

	if (c->ep_n == 0 || s < c->ep_t[0])
		return 0;
	while (lo < hi) {               /* the last epoch with start <= s */
		long mid = (lo + hi + 1) / 2;

		if (c->ep_t[mid] <= s)
			lo = mid;
		else
			hi = mid - 1;
	}
	return c->ep_L[lo];
}

/* z at the past time s (w in present units); -1 when the history failed. */
static int past(ctl *c, double s, double *z)
{
	int i;

	if (gb_history_eval(c->hist, s, z) != GB_OK) {
		c->hist_bad++;
		return -1;
	}
	if (c->has_w && c->ep_n > 0) {
		double f = exp(epoch_L(c, s) - c->L_now);

		for (i = 0; i < c->nx; i++)
			z[c->iw + i] *= f;
	}
	return 0;
}

/*
 * Delayed feedback at t: F of the state z, and (dF != NULL) the same sum of the w part:
 * the tangent's dF, or the second trajectory's F minus the first's. Returns -1 when the
 * history failed.
 */
static int feedback(ctl *c, double t, const double *z, double *F, double *dF)
{
	const gb_control_strategy *st = c->st;
	double zp[32], y_prev = z[st->output], w_prev = c->has_w ? z[c->iw + st->output] : 0;
	double sum = 0, dsum = 0, Rk = 1;
	long k;

	for (k = 0; k < c->nterms_on; k++) {
		double y, w;

		if (past(c, t - (double)(k + 1) * st->delay, zp) != 0)
			return -1;
		y = zp[st->output];
		w = c->has_w ? zp[c->iw + st->output] : 0;
		sum += Rk * (y - y_prev);
		dsum += Rk * (w - w_prev);   /* the tangent's dF, or the second
					      * trajectory's F minus the first's (F is linear) */
		y_prev = y;
		w_prev = w;
		Rk *= st->memory;
	}
	*F = st->gain * sum;
	if (dF != NULL)
		*dF = st->gain * dsum;
	return 0;
}

/* ---- the relay (bang-bang) ---- */

/* The output's rate of the field without control at (t, x), and its rate per unit u. */
static void out_rate(ctl *c, double t, const double *x, double *f, double *g)
{
	field_in in;
	double dx[3], jac[9], du[3];
	int o = c->st->output;

	in.sf = sin(c->m.eta * t);
	in.g = 1 + c->m.gamma * in.sf;
	in.mt = 0;
	in.mq = model_torque(c, t);
	in.cd = 1;
	in.sd = 0;
	in.uc = 0;
	field(c, x, &in, dx, jac, NULL, du);
	*f = dx[o];
	*g = du[o];
}

/*
 * y'(s) at a past time s: the rate of the history's interpolant (the dense output's
 * derivative); before tau = 0, the field's at the initial state. -1 when the history
 * failed.
 */
static int ydot_past(ctl *c, double s, double *yd)
{
	double zp[32], g;

	if (s < 0) {
		if (past(c, s, zp) != 0)
			return -1;
		out_rate(c, s, zp, yd, &g);
		return 0;
	}
	if (gb_history_eval_rate(c->hist, s, (size_t)c->st->output, yd) != GB_OK) {
		c->hist_bad++;
		return -1;
	}
	return 0;
}

/*
 * The relay's u at t, state z, when on: e' = y'(t) - y'(t - tau_d) = K mode with
 * mode = -sgn(e) at the switch-on, so u = [y'(t - tau_d) - f_y(x) + K mode] / g_y, f_y
 * and g_y the output's rate without control and per unit u.
 */
static int relay_u(ctl *c, double t, const double *z, double *u)
{
	double f, g, yd;

	if (!c->st->rates) {            /* the plain relay */
		*u = c->st->gain * (double)c->mode;
		return 0;
	}
	if (ydot_past(c, t - c->st->delay, &yd) != 0)
		return -1;
	out_rate(c, t, z, &f, &g);
	*u = (yd - f + c->st->gain * (double)c->mode) / g;
	return 0;
}

/* Log a switch of the relay at t (to mode m): its echoes are stops. */
static gb_status relay_log(ctl *c, double t, int m)
{
	if (c->sw_n == c->sw_cap) {
		long ncap = c->sw_cap ? 2 * c->sw_cap : 256;
		double *nt = realloc(c->sw_t, (size_t)ncap * sizeof *nt);

		if (nt == NULL)
			return GB_ENOMEM;
		c->sw_t = nt;
		c->sw_cap = ncap;
	}
	(void)m;
	c->sw_t[c->sw_n] = t;
	c->sw_n++;
	return GB_OK;
}

/* ---- the right-hand side ---- */

/* The continuous adaptive law's error: the held mean of y minus the target (y = beta: an
 * angle, so modulo 2 pi into [-pi, pi]; a rotating beta's mean then has a phase). */
static double hold_error(const ctl *c, const double *z)
{
	double e = z[5] - c->st->target;

	return c->st->output == 1 ? remainder(e, 2 * M_PI) : e;
}

static int ctl_rhs(double t, const double *z, double *dz, void *p)
{
	ctl *c = p;
	const gb_control_strategy *st = c->st;
	field_in in;
	double jac[9], dmu[3], du[3], dx[3], F = 0, dF = 0;
	int adaptive = st->kind == GB_CONTROL_ADAPTIVE, two = c->s->exp_method == GB_CONTROL_EXP_TWO_TRAJ;
	int i;

	if (adaptive)
		*param_field(&c->m, st->parameter) = z[3];
	in.sf = gb_forcing_sin(&c->forcing, t);
	in.g = 1 + c->m.gamma * in.sf;
	open_inputs(c, t, &in);
	if (c->on && st->kind == GB_CONTROL_DELAYED_FEEDBACK) {
		if (feedback(c, t, z, &F, &dF) != 0)
			return -1;
		in.uc = F;
	} else if (c->on && st->kind == GB_CONTROL_BANG_BANG && c->mode != 0) {
		if (relay_u(c, t, z, &in.uc) != 0)
			return -1;
	}
	field(c, z, &in, dx, c->w_on && !two ? jac : NULL, adaptive ? dmu : NULL, du);
	for (i = 0; i < 3; i++)
		dz[i] = dx[i];
	if (adaptive)
		dz[3] = c->on && c->hold
			? st->epsilon * gb_control_g_eval(st->G, hold_error(c, z)) : 0;
	if (c->hold) {
		dz[4] = z[st->output];
		dz[5] = 0;
	}
	if (!c->has_w)
		return 0;
	if (!c->w_on) {
		for (i = 0; i < c->nx; i++)
			dz[c->iw + i] = 0;
		return 0;
	}
	if (!two) {                     /* the linearised system */
		const double *w = z + c->iw;

		for (i = 0; i < 3; i++)
			dz[c->iw + i] = jac[3 * i] * w[0] + jac[3 * i + 1] * w[1] +
					jac[3 * i + 2] * w[2] + du[i] * dF;
		if (adaptive) {
			for (i = 0; i < 3; i++)
				dz[c->iw + i] += dmu[i] * w[3];
			dz[c->iw + 3] = c->on && c->hold
				? st->epsilon * g_deriv(st->G, hold_error(c, z)) * w[5] : 0;
		}
		if (c->hold) {
			dz[c->iw + 4] = w[st->output];
			dz[c->iw + 5] = 0;
		}
	} else {                        /* the second trajectory minus the first */
		double x2[3], dx2[3], F2 = F + dF;
		const double *w = z + c->iw;
		field_in in2 = in;

		for (i = 0; i < 3; i++)
			x2[i] = z[i] + w[i];
		if (adaptive) {
			*param_field(&c->m, st->parameter) = z[3] + w[3];
			in2.g = 1 + c->m.gamma * in.sf;
		}
		if (st->kind == GB_CONTROL_DELAYED_FEEDBACK && c->on)
			in2.uc = F2;
		if (st->kind == GB_CONTROL_BANG_BANG)   /* its own relay (rates = 0) */
			in2.uc = c->on ? st->gain * (double)c->mode2 : 0;
		field(c, x2, &in2, dx2, NULL, NULL, NULL);
		for (i = 0; i < 3; i++)
			dz[c->iw + i] = dx2[i] - dx[i];
		if (adaptive) {
			double e1 = c->hold ? hold_error(c, z) : 0;

			dz[c->iw + 3] = c->on && c->hold
				? st->epsilon * (gb_control_g_eval(st->G, e1 + w[5]) -
						 gb_control_g_eval(st->G, e1)) : 0;
			*param_field(&c->m, st->parameter) = z[3];
		}
		if (c->hold) {
			dz[c->iw + 4] = w[st->output];
			dz[c->iw + 5] = 0;
		}
	}
	return 0;
}

/* ---- checks ---- */

gb_status gb_control_check(const gb_control_spec *s, gb_error *err)
{
	const gb_control_strategy *st = &s->strategy;
	gb_status rc = gb_model_check(&s->model, err);
	double T;

	if (rc != GB_OK)
		return rc;
	rc = gb_model_check_state(&s->model, s->initial, "initial", err);
	if (rc != GB_OK)
		return rc;
	T = gb_model_period(&s->model);
	if (s->method == NULL)
		return gb_error_set(err, GB_EINVAL, "integrator/method", "no method");
	if (s->torque.kind != GB_TORQUE_NONE) {
		rc = gb_torque_check(&s->torque, err);
		if (rc != GB_OK)
			return rc;
	}
	if (s->periods < 1 || s->periods > 100000000)
		return gb_error_set(err, GB_EINVAL, "periods", "must be in [1, 1e8]");
	if (!(st->t_on >= 0) || !isfinite(st->t_on) ||
	    fabs(st->t_on / T - nearbyint(st->t_on / T)) > 1e-9)
		return gb_error_set(err, GB_EINVAL, "strategy/t_on_periods",
				    "t_on must be a whole number of forcing periods >= 0");
	if (s->transient_periods < 0 ||
	    (double)s->transient_periods > nearbyint(st->t_on / T) + (double)s->periods)
		return gb_error_set(err, GB_EINVAL, "transient_periods",
				    "must be in [0, t_on_periods + periods]");
	if (s->max_points == 1 || s->max_points > 10000000)
		return gb_error_set(err, GB_EINVAL, "output/max_points", "must be 0 or in [2, 1e7]");
	if (s->last_periods < 0 || s->last_periods > s->periods)
		return gb_error_set(err, GB_EINVAL, "last_periods", "must be in [0, periods]");
	if (s->exponent_periods < 0 || s->exponent_periods > s->periods)
		return gb_error_set(err, GB_EINVAL, "exponent_periods", "must be in [0, periods]");
	if (!(s->settle_tol >= 0) || !isfinite(s->settle_tol))
		return gb_error_set(err, GB_EINVAL, "settle_tol", "must be >= 0 and finite");
	if (s->settle_period < 0 || s->settle_period > 64)
		return gb_error_set(err, GB_EINVAL, "settle_period", "must be in [0, 64]");
	if (!(s->renormalize >= 0) || !isfinite(s->renormalize))
		return gb_error_set(err, GB_EINVAL, "renormalize", "must be >= 0 and finite");
	if (s->blocks < 0 || s->blocks > 1000)
		return gb_error_set(err, GB_EINVAL, "blocks", "must be in [0, 1000]");
	if (st->output < 0 || st->output > 2)
		return gb_error_set(err, GB_EINVAL, "strategy/output", "must be 0, 1 or 2");
	switch (st->kind) {
	case GB_CONTROL_NONE:
		break;
	case GB_CONTROL_CONSTANT_TORQUE:
		if (!isfinite(st->value) || fabs(st->value) > GB_MODEL_VALUE_MAX)
			return gb_error_set(err, GB_EINVAL, "strategy/value", "must be finite");
		break;
	case GB_CONTROL_PERIODIC_TORQUE:
		if (!isfinite(st->amplitude) || fabs(st->amplitude) > GB_MODEL_VALUE_MAX)
			return gb_error_set(err, GB_EINVAL, "strategy/amplitude", "must be finite");
		if (!(st->omega > 0) || !isfinite(st->omega))
			return gb_error_set(err, GB_EINVAL, "strategy/omega", "must be > 0");
		if (!isfinite(st->phase))
			return gb_error_set(err, GB_EINVAL, "strategy/phase", "must be finite");
		break;
	case GB_CONTROL_DITHER:
		if (!isfinite(st->amplitude) || fabs(st->amplitude) > GB_MODEL_VALUE_MAX)
			return gb_error_set(err, GB_EINVAL, "strategy/amplitude", "must be finite");
		if (!(st->frequency > 0) || !(st->frequency <= 1e6))
			return gb_error_set(err, GB_EINVAL, "strategy/frequency",
					    "must be in (0, 1e6] cycles per tau unit");
		if (st->where != GB_DITHER_NONLINEARITY && st->where != GB_DITHER_TORQUE)
			return gb_error_set(err, GB_EINVAL, "strategy/where", "unknown");
		break;
	case GB_CONTROL_DELAYED_FEEDBACK:
	case GB_CONTROL_BANG_BANG:
		if (!isfinite(st->gain) || fabs(st->gain) > GB_MODEL_VALUE_MAX)
			return gb_error_set(err, GB_EINVAL, "strategy/gain", "must be finite");
		if (!(st->delay > 0) || !(st->delay <= 64 * T))
			return gb_error_set(err, GB_EINVAL, "strategy/delay_periods",
					    "tau_d must be in (0, 64 T]");
		if ((int)st->channel < 0 || st->channel > GB_CONTROL_CHANNEL_X3)
			return gb_error_set(err, GB_EINVAL, "strategy/channel", "unknown");
		if (st->kind == GB_CONTROL_DELAYED_FEEDBACK &&
		    !(st->memory >= 0 && st->memory <= GB_CONTROL_MEMORY_MAX))
			return gb_error_set(err, GB_EINVAL, "strategy/memory",
					    "R must be in [0, %g]", GB_CONTROL_MEMORY_MAX);
		if (st->kind == GB_CONTROL_BANG_BANG) {
			if (!(st->threshold > 0) || !isfinite(st->threshold))
				return gb_error_set(err, GB_EINVAL, "strategy/threshold",
						    "delta must be > 0");
			int o = st->output, ch = (int)st->channel;

			if (st->rates &&
			    !((o == 0 && (ch == GB_CONTROL_CHANNEL_ALPHA || ch == GB_CONTROL_CHANNEL_X1)) ||
			      (o == 2 && (ch == GB_CONTROL_CHANNEL_BETA || ch == GB_CONTROL_CHANNEL_X3))))
				return gb_error_set(err, GB_EINVAL, "strategy/channel",
						    "the relay needs a channel whose control reaches the "
						    "output's rate everywhere: alpha_dot with alpha or x1, "
						    "beta_dot with beta or x3");
			if (!(st->release >= 0 && st->release < 1))
				return gb_error_set(err, GB_EINVAL, "strategy/release",
						    "must be in [0, 1)");
		}
		break;
	case GB_CONTROL_ADAPTIVE:
		if ((int)st->parameter < 0 || st->parameter > GB_CONTROL_PARAM_K2)
			return gb_error_set(err, GB_EINVAL, "strategy/parameter", "unknown");
		if ((int)st->G < 0 || st->G > GB_CONTROL_G_LOGISTIC)
			return gb_error_set(err, GB_EINVAL, "strategy/G", "unknown");
		if (!isfinite(st->epsilon) || fabs(st->epsilon) > GB_MODEL_VALUE_MAX)
			return gb_error_set(err, GB_EINVAL, "strategy/epsilon", "must be finite");
		if (!isfinite(st->target))
			return gb_error_set(err, GB_EINVAL, "strategy/target", "must be finite");
		break;
	default:
		return gb_error_set(err, GB_EINVAL, "strategy/type", "unknown strategy");
	}
	return GB_OK;
}

/* ---- the run ---- */

typedef struct run {
	ctl c;
	gb_ode *ode;
	gb_ode_system sys;
	gb_ode_opts opts;
	double z[32], zb[32], zs[32], z0[32]; /* state, before the step, scratch, at 0 */
	double t_on, t_end, t_out;  /* switch-on, end, start of the output */
	long n_on;                  /* t_on / T */
	long k_delay;               /* next delay stop t_on + k_delay tau_d */
	double dt_r;                /* renormalisation interval */
	long j_r, n_r;              /* next renormalisation index (1-based), total */
	long MA;                    /* renormalisations before the averaging */
	gb_lya_acc acc;
	long sec_next;              /* next section index n (time n T) */
	size_t i_sample;            /* next sample */
	double on_time;             /* bang-bang: time with u != 0 in this period */
	double ev_t;                /* relay: pending switch time (INFINITY: none) */
	int ev_mode;                /* the mode from then on */
	int ev_mode2;               /* and the second trajectory's */
	double mu_min, mu_max, mu_sum;   /* adaptive: over this period (mu_sum: integral) */
	double mu_mean_prev, mu_mean;    /* adaptive: means of the last two periods */
	double umax;                /* max |u| in this period */
	double q;                   /* integral of u^2 over this period (track_step) */
	double u_prev;              /* |u| at the last step's end */
	long kp;                    /* controlled periods completed */
	long L;                     /* the effort's tail */
	size_t nsec;                /* section points stored */
	size_t nmax;                /* samples asked for */
	gb_control_result *res;
	gb_progress_fn progress;
	void *pctx;
	double wall_last;           /* last call of progress */
	unsigned long steps;
} run;

static gb_status fail(gb_error *err, gb_status rc, const run *r, const char *what)
{
	return gb_error_set(err, rc, "integrator", "%s at tau = %.17g: %s", what,
			    gb_ode_t(r->ode), gb_status_str(rc));
}

/* The control signal u at t for state z (whose past is pushed). */
static double signal(run *r, double t, const double *z)
{
	ctl *c = &r->c;
	const gb_control_strategy *st = c->st;
	field_in in;
	double F = 0;

	if (!c->on)
		return 0;
	in.sf = 0;
	in.g = 1;
	open_inputs(c, t, &in);
	switch (st->kind) {
	case GB_CONTROL_ADAPTIVE:
		return z[3] - c->mu0;
	case GB_CONTROL_DITHER:
		if (st->where == GB_DITHER_NONLINEARITY)
			return st->averaged ? 0 : gb_torque_value(&c->sq, c->piece, t);
		return in.mt;
	case GB_CONTROL_DELAYED_FEEDBACK:
		if (feedback(c, t, z, &F, NULL) != 0)
			return NAN;
		return F;
	case GB_CONTROL_BANG_BANG:
		if (c->mode == 0)
			return 0;
		if (relay_u(c, t, z, &F) != 0)
			return NAN;
		return F;
	default:
		return in.mt;
	}
}

/* The second trajectory has its own relay (TWO_TRAJ while the difference runs). */
static int relay_two(const ctl *c)
{
	return c->w_on && c->s->exp_method == GB_CONTROL_EXP_TWO_TRAJ;
}

/*
 * Relay: e at time t inside the last step (dense output) or at its end, and e2, the
 * second trajectory's (e when it has none).
 */
static int relay_e(run *r, double t, double *e, double *e2)
{
	ctl *c = &r->c;
	double zp[32];
	int o = c->st->output;

	if (t == gb_ode_t(r->ode))
		memcpy(r->zs, gb_ode_x(r->ode), (size_t)c->n * sizeof(double));
	else if (gb_ode_dense(r->ode, t, r->zs) != GB_OK)
		return -1;
	if (past(c, t - c->st->delay, zp) != 0)
		return -1;
	*e = r->zs[o] - zp[o];
	*e2 = relay_two(c) ? *e + r->zs[c->iw + o] - zp[c->iw + o] : *e;
	return 0;
}

/* The mode the relay wants at e given the present mode. */
static int relay_want(const ctl *c, int mode, double e)
{
	double d = c->st->threshold, rel = c->st->release > 0 ? c->st->release : 0.5;

	if (mode == 0)
		return fabs(e) >= d ? (e > 0 ? -1 : 1) : 0;
	return fabs(e) <= rel * d ? 0 : mode;
}

/* Whether either relay wants another mode at t (the wanted modes in m1, m2); -1 when
 * the history failed. */
static int relay_changes(run *r, double t, int *m1, int *m2)
{
	ctl *c = &r->c;
	double e, e2;

	if (relay_e(r, t, &e, &e2) != 0)
		return -1;
	*m1 = relay_want(c, c->mode, e);
	*m2 = relay_two(c) ? relay_want(c, c->mode2, e2) : c->mode2;
	return *m1 != c->mode || *m2 != c->mode2;
}

/*
 * After a step [a, b] with the relays in their modes: the first time in (a, b] at which
 * either (the run's, or the second trajectory's) wants another mode, located by
 * bisection (GB_CONTROL_EVENT_TOL), or INFINITY; the modes wanted then in *newmode,
 * *newmode2.
 */
static int relay_scan(run *r, double a, double b, double *tc, int *newmode, int *newmode2)
{
	double lo = a;
	int i, k, m1, m2, ch;

	*tc = INFINITY;
	for (i = 1; i <= SCAN_POINTS; i++) {
		double t = i == SCAN_POINTS ? b : a + (b - a) * (double)i / SCAN_POINTS;

		ch = relay_changes(r, t, &m1, &m2);
		if (ch < 0)
			return -1;
		if (ch) {
			double hi = t;

			for (k = 0; k < BISECT_MAX && hi - lo > GB_CONTROL_EVENT_TOL; k++) {
				double mid = 0.5 * (lo + hi);

				ch = relay_changes(r, mid, &m1, &m2);
				if (ch < 0)
					return -1;
				if (ch)
					hi = mid;
				else
					lo = mid;
			}
			if (relay_changes(r, hi, &m1, &m2) < 0)
				return -1;
			*tc = hi;
			*newmode = m1;
			*newmode2 = m2;
			return 0;
		}
		lo = t;
	}
	return 0;
}

/*
 * The relays switch at t (state z, the history pushed to t) to modes nm (the run's)
 * and nm2 (the second trajectory's). A switch of the run's relay with the tangent on
 * is a jump of the field by df = g (u+ - u-) (g = df/du at x) at a time that depends
 * on the state: e(t_s) = threshold, so a tangent w moves it by dt = -de / e'(t_s-),
 * de = w_y(t_s) - w_y(t_s - tau_d) (the delayed tangent from the history), e'(t_s-) =
 * y'(t_s) - y'(t_s - tau_d) with the field before the switch. The perturbed
 * trajectory keeps the old field for dt, so w jumps by -df dt (the saltation matrix
 * I + df n^T / (n^T f-) of the switching surface, with the delay in n). Sets *zchg
 * when z changed.
 */
static gb_status relay_switch(run *r, double t, double *z, int nm, int nm2, int *zchg)
{
	ctl *c = &r->c;
	const gb_control_strategy *st = c->st;
	gb_status rc;

	if (nm != c->mode && c->w_on && c->s->exp_method == GB_CONTROL_EXP_TANGENT) {
		double zp[32], yd, dx[3], du[3], jac[9], ep, de;
		field_in in;
		int o = st->output, i;

		if (past(c, t - st->delay, zp) != 0 || ydot_past(c, t - st->delay, &yd) != 0)
			return GB_EINTERNAL;
		in.sf = gb_forcing_sin(&c->forcing, t);
		in.g = 1 + c->m.gamma * in.sf;
		open_inputs(c, t, &in);
		in.uc = st->gain * (double)c->mode;
		field(c, z, &in, dx, jac, NULL, du);
		ep = dx[o] - yd;
		de = z[c->iw + o] - zp[c->iw + o];
		if (ep != 0 && isfinite(de / ep)) {   /* a grazing switch (e' = 0): none */
			for (i = 0; i < 3; i++)
				z[c->iw + i] += du[i] * st->gain * (double)(nm - c->mode) * de / ep;
			*zchg = 1;
		}
	}
	if (nm != c->mode) {
		rc = relay_log(c, t, nm);
		if (rc != GB_OK)
			return rc;
		c->mode = nm;
		r->res->stops_switch++;
	}
	c->mode2 = nm2;
	return GB_OK;
}

/* The tangent's renormalisation at t: the segment norm, the epoch, the log. */
static gb_status renormalize(run *r, double t, double *logr)
{
	ctl *c = &r->c;
	double zp[32], sum = 0, nu;
	int i, j, pts = c->delay ? SEG_POINTS : 1;
	double seg = c->delay ? c->st->delay : 0;

	memcpy(r->z, gb_ode_x(r->ode), (size_t)c->n * sizeof(double));
	for (j = 0; j < pts; j++) {
		const double *w = r->z + c->iw;

		if (j > 0) {
			if (past(c, t - seg * (double)j / pts, zp) != 0)
				return GB_EINTERNAL;
			w = zp + c->iw;
		}
		for (i = 0; i < c->nx; i++)
			sum += w[i] * w[i];
	}
	nu = sqrt(sum / pts);
	if (c->s->exp_method == GB_CONTROL_EXP_TWO_TRAJ)
		nu /= GB_CONTROL_TWO_TRAJ_D0;
	if (!(nu > 0) || !isfinite(nu))
		return GB_ENONFINITE;
	for (i = 0; i < c->nx; i++)
		r->z[c->iw + i] /= nu;
	*logr = log(nu);
	c->L_now += *logr;
	if (c->delay) {
		if (c->ep_n == c->ep_cap)
			return GB_EINTERNAL;
		c->ep_t[c->ep_n] = t;
		c->ep_L[c->ep_n] = c->L_now;
		c->ep_n++;
	}
	return gb_ode_set_state(r->ode, r->z);
}

/* The settle test over the section points from index i_on on (control_impl.h). */
void gb_control_settle(const gb_control_spec *s, gb_control_result *res, long i_on)
{
	long p = s->settle_period > 0 ? s->settle_period
		: (s->strategy.kind == GB_CONTROL_DELAYED_FEEDBACK
		   ? lround(fmax(1, s->strategy.delay / gb_model_period(&s->model))) : 1);
	double tol = s->settle_tol > 0 ? s->settle_tol : 1e-6;
	long i, first = -1;

	for (i = (long)res->n_section - 1; i >= i_on + p; i--) {
		const double *a = res->section_x + 3 * i, *b = a - 3 * p;
		double db = remainder(a[1] - b[1], 2 * M_PI);
		double d = fmax(fabs(a[0] - b[0]), fmax(fabs(db), fabs(a[2] - b[2])));

		if (!(d <= tol))
			break;
		first = i - p;
	}
	res->settled = first >= 0;
	res->settle_time = first >= 0 ? res->section_t[first] : NAN;
}


static void phi_const(double t, double *x, void *ctx)
{
	const run *r = ctx;

	(void)t;
	memcpy(x, r->z0, (size_t)r->c.n * sizeof *x);
}

/* u (and for the relay e) at t: the period's max, the tail's max |e|. */
static void track(run *r, double t, const double *z)
{
	ctl *c = &r->c;
	double u, zp[32];

	if (!c->on || !(t > r->t_on))
		return;
	u = signal(r, t, z);
	r->umax = fmax(r->umax, fabs(u));
	if (c->st->kind == GB_CONTROL_BANG_BANG && r->kp >= c->s->periods - r->L) {
		int o = c->st->output;

		if (past(c, t - c->st->delay, zp) == 0)
			r->res->e_max_last = fmax(r->res->e_max_last, fabs(z[o] - zp[o]));
	}
}

/* |u| at t inside the last step [a, b] (dense output; at b the step's end). */
static double u_abs(run *r, double t, double b)
{
	ctl *c = &r->c;

	if (t >= b)
		memcpy(r->zs, gb_ode_x(r->ode), (size_t)c->n * sizeof(double));
	else if (gb_ode_dense(r->ode, t, r->zs) != GB_OK)
		return NAN;
	return fabs(signal(r, t, r->zs));
}

/*
 * The step [a, b] in the period's effort: the integral of u^2 by 4-point Gauss-Legendre
 * on the dense output (exact for the signals constant over a step: a constant torque,
 * dither, the plain relay, the sampled adaptive law; one value does for those), and
 * max |u| over the nodes and the ends (the end b is track's). Where the largest of them
 * is at or above the period's max so far, a golden-section search between its neighbours
 * (within the step) finds the peak (its time to 7e-5 of their spacing, a smooth peak's value
 * to the square of that). The weights are positive and sum to b - a, so the RMS, the
 * square root of the mean of the node values squared, is never above the max.
 */
static void track_step(run *r, double a, double b)
{
	static const double xg[4] = { -0.86113631159405258, -0.33998104358485626,
				      0.33998104358485626, 0.86113631159405258 };
	static const double wg[4] = { 0.34785484513745386, 0.65214515486254614,
				      0.65214515486254614, 0.34785484513745386 };
	ctl *c = &r->c;
	const gb_control_strategy *st = c->st;
	double tt[6], v[6], h = b - a, best;
	int i, ib = 0, k;

	if (!c->on || !(h > 0) || st->kind == GB_CONTROL_NONE)   /* u = 0 */
		return;
	if (st->kind == GB_CONTROL_CONSTANT_TORQUE || st->kind == GB_CONTROL_DITHER ||
	    (st->kind == GB_CONTROL_BANG_BANG && !st->rates) ||
	    (st->kind == GB_CONTROL_ADAPTIVE && st->sampled)) {
		double u = u_abs(r, a + 0.5 * h, b);

		r->q += u * u * h;
		r->umax = fmax(r->umax, u);
		r->u_prev = u;
		return;
	}
	tt[0] = a;
	v[0] = r->u_prev;
	for (i = 0; i < 4; i++) {
		tt[i + 1] = a + 0.5 * h * (1 + xg[i]);
		v[i + 1] = u_abs(r, tt[i + 1], b);
		r->q += 0.5 * h * wg[i] * v[i + 1] * v[i + 1];
	}
	tt[5] = b;
	v[5] = u_abs(r, b, b);
	r->u_prev = v[5];
	for (i = 1; i < 6; i++)
		if (v[i] > v[ib])
			ib = i;
	best = v[ib];
	if (best >= r->umax) {  /* the period's max may be near: golden section */
		const double g = 0.5 * (sqrt(5.0) - 1);
		double lo = tt[ib > 0 ? ib - 1 : 0], hi = tt[ib < 5 ? ib + 1 : 5];
		double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
		double f1 = u_abs(r, x1, b), f2 = u_abs(r, x2, b);

		for (k = 0; k < GOLDEN_STEPS; k++) {
			if (f1 >= f2) {
				hi = x2;
				x2 = x1;
				f2 = f1;
				x1 = hi - g * (hi - lo);
				f1 = u_abs(r, x1, b);
			} else {
				lo = x1;
				x1 = x2;
				f1 = f2;
				x2 = lo + g * (hi - lo);
				f2 = u_abs(r, x2, b);
			}
			best = fmax(best, fmax(f1, f2));
		}
	}
	r->umax = fmax(r->umax, best);
}

/* The samples of the time history in [a, b] (the last step, or the start when a = b). */
static gb_status samples(run *r, double a, double b)
{
	gb_control_result *res = r->res;
	ctl *c = &r->c;

	while (r->i_sample < r->nmax) {
		size_t i = r->i_sample;
		double t = i + 1 == r->nmax ? r->t_end
			 : r->t_out + (r->t_end - r->t_out) * (double)i / (double)(r->nmax - 1);
		double *zi = r->zs;

		if (t > b)
			break;
		if (t >= b || a == b) {
			memcpy(zi, gb_ode_x(r->ode), (size_t)c->n * sizeof(double));
		} else if (gb_ode_dense(r->ode, fmax(t, a), zi) != GB_OK) {
			return GB_ENONFINITE;
		}
		res->t[i] = t;
		memcpy(res->x + 3 * i, zi, 3 * sizeof(double));
		res->u[i] = signal(r, t, zi);
		if (res->mu != NULL)
			res->mu[i] = zi[3];
		track(r, t, zi);
		r->i_sample++;
	}
	return GB_OK;
}

/* Things that happen at a section time b = n T. Sets *zchg when z changed. */
static void at_section(run *r, int *zchg)
{
	gb_control_result *res = r->res;
	ctl *c = &r->c;
	const gb_control_strategy *st = c->st;
	long n = r->sec_next;
	double b = (double)n * r->c.T;

	if (n >= c->s->transient_periods && r->nsec < res->n_section) {
		res->section_t[r->nsec] = b;
		memcpy(res->section_x + 3 * r->nsec, r->z, 3 * sizeof(double));
		r->nsec++;
	}
	if (c->on && n > r->n_on && r->kp < c->s->periods) {
		long k = r->kp;
		res->effort_rms[k] = sqrt(fmax(0, r->q) / c->T);
		res->effort_max[k] = r->umax;
		if (res->switching != NULL)
			res->switching[k] = r->on_time / c->T;
		r->q = 0;
		r->umax = 0;
		r->on_time = 0;
		if (st->kind == GB_CONTROL_ADAPTIVE) {
			r->mu_mean_prev = r->mu_mean;
			r->mu_mean = r->mu_sum / c->T;
			res->mu_ripple = r->mu_max - r->mu_min;
			r->mu_sum = 0;
			r->mu_min = r->mu_max = r->z[3];
		}
		r->kp++;
	}
	if (c->on && st->kind == GB_CONTROL_ADAPTIVE && st->sampled && r->kp < c->s->periods) {
		double e = r->z[st->output] - st->target;

		r->z[3] += c->T * st->epsilon * gb_control_g_eval(st->G, e);
		if (c->w_on && c->s->exp_method == GB_CONTROL_EXP_TANGENT) {
			r->z[c->iw + 3] += c->T * st->epsilon * g_deriv(st->G, e) *
					   r->z[c->iw + st->output];
		} else if (c->w_on) {
			r->z[c->iw + 3] += c->T * st->epsilon *
				(gb_control_g_eval(st->G, e + r->z[c->iw + st->output]) -
				 gb_control_g_eval(st->G, e));
		}
		r->mu_min = r->mu_max = r->z[3];
		*zchg = 1;
	}
	if (c->hold && n >= 1) {        /* the period's mean of y, held; I starts again */
		r->z[5] = r->z[4] / c->T;
		r->z[4] = 0;
		if (c->w_on) {          /* linear in I: the tangent and the difference alike */
			r->z[c->iw + 5] = r->z[c->iw + 4] / c->T;
			r->z[c->iw + 4] = 0;
		}
		*zchg = 1;
	}
	r->sec_next++;
}

/* Switch the control on at t_on (the state is in r->z). */
static gb_status switch_on(run *r)
{
	ctl *c = &r->c;
	const gb_control_strategy *st = c->st;
	int i;

	c->on = 1;
	c->piece = 0;
	c->nterms_on = 1;
	r->k_delay = 1;
	if (st->kind == GB_CONTROL_BANG_BANG) {
		double zp[32];
		int o = st->output;

		if (past(c, r->t_on - st->delay, zp) != 0)
			return GB_EINTERNAL;
		c->mode = relay_want(c, 0, r->z[o] - zp[o]);
		c->mode2 = c->mode;
		if (relay_log(c, r->t_on, c->mode) != GB_OK)
			return GB_ENOMEM;
	}
	if (c->has_w) {
		double w0 = 1 / sqrt((double)c->nx);

		if (c->s->exp_method == GB_CONTROL_EXP_TWO_TRAJ)
			w0 *= GB_CONTROL_TWO_TRAJ_D0;
		c->w_on = 1;
		for (i = 0; i < c->nx; i++)
			r->z[c->iw + i] = w0;
	}
	if (st->kind == GB_CONTROL_BANG_BANG && relay_two(c)) {
		double zp[32];     /* the second trajectory's history before t_on is the run's */
		int o = st->output;

		if (past(c, r->t_on - st->delay, zp) != 0)
			return GB_EINTERNAL;
		c->mode2 = relay_want(c, 0, r->z[o] + r->z[c->iw + o] - zp[o]);
	}
	if (st->kind == GB_CONTROL_ADAPTIVE)
		r->mu_min = r->mu_max = r->z[3];
	return GB_OK;
}

static gb_status alloc_result(run *r, gb_control_result *res)
{
	const gb_control_spec *s = r->c.s;
	long np = s->periods;

	res->n_section = (size_t)(r->n_on + np - s->transient_periods + 1);
	res->section_t = malloc(res->n_section * sizeof(double));
	res->section_x = malloc(3 * res->n_section * sizeof(double));
	res->n = s->max_points;
	if (res->n > 0) {
		res->t = malloc(res->n * sizeof(double));
		res->x = malloc(3 * res->n * sizeof(double));
		res->u = malloc(res->n * sizeof(double));
		if (s->strategy.kind == GB_CONTROL_ADAPTIVE)
			res->mu = malloc(res->n * sizeof(double));
	}
	res->n_periods = np;
	res->effort_rms = calloc((size_t)np, sizeof(double));
	res->effort_max = calloc((size_t)np, sizeof(double));
	if (s->strategy.kind == GB_CONTROL_BANG_BANG)
		res->switching = calloc((size_t)np, sizeof(double));
	if (res->section_t == NULL || res->section_x == NULL || res->effort_rms == NULL ||
	    res->effort_max == NULL ||
	    (res->n > 0 && (res->t == NULL || res->x == NULL || res->u == NULL)) ||
	    (s->strategy.kind == GB_CONTROL_ADAPTIVE && res->n > 0 && res->mu == NULL) ||
	    (s->strategy.kind == GB_CONTROL_BANG_BANG && res->switching == NULL))
		return GB_ENOMEM;
	return GB_OK;
}

/* The next stop after the present time. */
static double next_stop(const run *r)
{
	const ctl *c = &r->c;
	const gb_control_strategy *st = c->st;
	double stop = fmin((double)r->sec_next * c->T, r->t_end);

	if (!c->on)
		stop = fmin(stop, r->t_on);
	if (c->s->torque.kind != GB_TORQUE_NONE)
		stop = fmin(stop, gb_torque_switch_after(&c->s->torque, c->tq_piece));
	if (c->on && c->delay)
		stop = fmin(stop, r->t_on + (double)r->k_delay * st->delay);
	if (c->on && st->kind == GB_CONTROL_DITHER && !st->averaged)
		stop = fmin(stop, gb_torque_switch_after(&c->sq, c->piece));
	if (c->w_on && r->j_r <= r->n_r)
		stop = fmin(stop, r->t_on + (double)r->j_r * r->dt_r);
	if (c->on && st->kind == GB_CONTROL_BANG_BANG) {
		int k;

		stop = fmin(stop, r->ev_t);
		for (k = 1; st->rates && k <= GB_CONTROL_RELAY_DEPTH; k++)
			if (c->sw_p[k] < c->sw_n)
				stop = fmin(stop, c->sw_t[c->sw_p[k]] + (double)k * st->delay);
	}
	return stop;
}

/*
 * Two stops computed by different products (t_on + k tau_d and n T) may differ in the
 * last bits where they are the same time: the one the step landed on stands for both.
 */
static int at(double b, double t)
{
	return isfinite(t) && fabs(b - t) <= 64 * DBL_EPSILON * fmax(fabs(b), fabs(t));
}

static int poll(run *r, double t)
{
	double w;

	if (r->progress == NULL)
		return 0;
	w = now_s();
	if (w - r->wall_last < 0.005)
		return 0;
	r->wall_last = w;
	return r->progress(t / r->t_end, r->pctx);
}

/*
 * The renormalisation stop t_on + j_r dt_r reached at b (the tangent's norm into the
 * sums; j_r = 0 is switch-on itself, where the norm is 1 and nothing is summed).
 */
static gb_status renorm_stop(run *r, double b)
{
	ctl *c = &r->c;
	const gb_control_strategy *st = c->st;
	gb_status rc;
	double l[3] = { 0, 0, 0 };

	rc = renormalize(r, b, &l[0]);
	if (rc != GB_OK)
		return rc;
	if (st->kind == GB_CONTROL_BANG_BANG && relay_two(c)) {
		/* the second trajectory moved: its relay as it wants there */
		int m1, m2;

		if (relay_changes(r, b, &m1, &m2) < 0)
			return GB_EINTERNAL;
		if (m2 != c->mode2) {
			c->mode2 = m2;
			r->res->events++;
			rc = gb_ode_refresh(r->ode);
			if (rc != GB_OK)
				return rc;
		}
	}
	gb_lya_acc_add(&r->acc, r->j_r - r->MA, l);
	r->j_r++;
	r->res->renormalizations++;
	memcpy(r->z, gb_ode_x(r->ode), (size_t)c->n * sizeof(double));
	return GB_OK;
}

/*
 * The stops at the end b of an accepted step (pushed), in order: switch-on, delay
 * stop, dither switch, relay switch, renormalisation, section time.
 */
static gb_status at_stops(run *r, double b)
{
	ctl *c = &r->c;
	const gb_control_strategy *st = c->st;
	int zchg = 0, fchg = 0;
	gb_status rc;

	memcpy(r->z, gb_ode_x(r->ode), (size_t)c->n * sizeof(double));
	if (c->s->torque.kind != GB_TORQUE_NONE &&
	    at(b, gb_torque_switch_after(&c->s->torque, c->tq_piece))) {
		c->tq_piece++;
		r->res->stops_switch++;
		fchg = 1;
	}
	if (!c->on && at(b, r->t_on)) {
		rc = switch_on(r);
		if (rc != GB_OK)
			return rc;
		zchg = fchg = 1;
	} else if (c->on) {
		if (c->delay && at(b, r->t_on + (double)r->k_delay * st->delay)) {
			r->k_delay++;
			if (r->k_delay <= c->nterms)
				c->nterms_on = r->k_delay;
			r->res->stops_delay++;
			fchg = 1;
		}
		if (st->kind == GB_CONTROL_DITHER && !st->averaged &&
		    at(b, gb_torque_switch_after(&c->sq, c->piece))) {
			c->piece++;
			r->res->stops_switch++;
			fchg = 1;
		}
		if (st->kind == GB_CONTROL_BANG_BANG && at(b, r->ev_t)) {
			r->ev_t = INFINITY;
			fchg = 1;
			rc = relay_switch(r, b, r->z, r->ev_mode, r->ev_mode2, &zchg);
			if (rc != GB_OK)
				return rc;
		}
		if (st->kind == GB_CONTROL_BANG_BANG && st->rates) {   /* echoes of switches */
			int k;

			for (k = 1; k <= GB_CONTROL_RELAY_DEPTH; k++)
				while (c->sw_p[k] < c->sw_n &&
				       (c->sw_t[c->sw_p[k]] + (double)k * st->delay <= b ||
					at(b, c->sw_t[c->sw_p[k]] + (double)k * st->delay))) {
					if (at(b, c->sw_t[c->sw_p[k]] + (double)k * st->delay)) {
						fchg = 1;
						r->res->stops_delay++;
					}
					c->sw_p[k]++;
				}
		}
	}
	if (zchg) {
		rc = gb_ode_set_state(r->ode, r->z);
		if (rc != GB_OK)
			return rc;
		zchg = 0;
	}
	if (fchg) {
		rc = gb_ode_refresh(r->ode);
		if (rc != GB_OK)
			return rc;
	}
	if (c->w_on && r->j_r <= r->n_r && at(b, r->t_on + (double)r->j_r * r->dt_r)) {
		rc = renorm_stop(r, b);
		if (rc != GB_OK)
			return rc;
	}
	if (at(b, (double)r->sec_next * c->T)) {
		at_section(r, &zchg);
		if (zchg) {
			rc = gb_ode_set_state(r->ode, r->z);
			if (rc != GB_OK)
				return rc;
		}
		if (r->progress != NULL && r->progress(b / r->t_end, r->pctx))
			return GB_ECANCELED;
	}
	return GB_OK;
}

gb_status gb_control_run(const gb_control_spec *s, gb_progress_fn progress, void *ctx,
			 gb_control_result *res, gb_error *err)
{
	const gb_control_strategy *st = &s->strategy;
	double wall0 = now_s();
	run *r = NULL;
	ctl *c;
	gb_status rc;
	long q_r, E, B;

	memset(res, 0, sizeof *res);
	rc = gb_control_check(s, err);
	if (rc != GB_OK)
		return rc;
	r = calloc(1, sizeof *r);
	if (r == NULL)
		return gb_error_set(err, GB_ENOMEM, "", "out of memory for the control run");
	c = &r->c;
	r->res = res;
	r->progress = progress;
	r->pctx = ctx;
	c->s = s;
	c->st = st;
	c->m = s->model;
	c->T = gb_model_period(&s->model);
	c->hold = st->kind == GB_CONTROL_ADAPTIVE && !st->sampled;
	c->nx = c->hold ? 6 : st->kind == GB_CONTROL_ADAPTIVE ? 4 : 3;
	c->has_w = s->exponent && !(st->kind == GB_CONTROL_BANG_BANG && st->rates);
	c->iw = c->nx;
	c->n = c->iw + (c->has_w ? c->nx : 0);
	c->delay = st->kind == GB_CONTROL_DELAYED_FEEDBACK || st->kind == GB_CONTROL_BANG_BANG;
	gb_forcing_init(&c->forcing, s->model.eta);
	if (st->kind == GB_CONTROL_ADAPTIVE)
		c->mu0 = *param_field(&c->m, st->parameter);
	c->tq_piece = gb_torque_piece(&s->torque, 0);
	if (st->kind == GB_CONTROL_DITHER) {
		c->sq.kind = GB_TORQUE_SQUARE;
		c->sq.amplitude = st->amplitude;
		c->sq.frequency = st->frequency;
	}
	c->nterms = 1;
	if (st->kind == GB_CONTROL_DELAYED_FEEDBACK && st->memory > 0)
		c->nterms = lround(fmin(GB_CONTROL_MEMORY_TERMS_MAX,
					ceil(log(GB_CONTROL_MEMORY_EPS) / log(st->memory))));
	r->n_on = lround(st->t_on / c->T);
	r->t_on = (double)r->n_on * c->T;
	c->sq.t_on = r->t_on;
	r->t_end = (double)(r->n_on + s->periods) * c->T;
	r->t_out = (double)s->transient_periods * c->T;
	r->nmax = s->max_points;
	r->L = s->last_periods > 0 ? s->last_periods : (s->periods / 4 > 0 ? s->periods / 4 : 1);
	r->ev_t = INFINITY;
	memcpy(r->z0, s->initial, 3 * sizeof(double));
	if (st->kind == GB_CONTROL_ADAPTIVE)
		r->z0[3] = c->mu0;
	if (c->hold) {                  /* no period seen at tau = 0: no error held */
		r->z0[4] = 0;
		r->z0[5] = st->target;
	}
	/* the exponent's renormalisations: q_r per period over the controlled periods */
	q_r = s->renormalize > 0 ? lround(fmax(1.0, c->T / s->renormalize)) : 16;
	r->dt_r = c->T / (double)q_r;
	r->n_r = s->periods * q_r;
	E = s->exponent_periods > 0 ? s->exponent_periods
				    : (s->periods / 2 > 0 ? s->periods / 2 : 1);
	r->MA = (s->periods - E) * q_r;
	B = s->blocks > 0 ? s->blocks : 10;
	if (B > E * q_r)
		B = E * q_r;
	gb_lya_acc_init(&r->acc, E * q_r, B, r->dt_r);
	rc = alloc_result(r, res);
	if (rc != GB_OK) {
		gb_error_set(err, rc, "", "out of memory for the control result");
		goto out;
	}
	if (c->has_w && c->delay) {
		c->ep_cap = r->n_r + 1;
		c->ep_t = malloc((size_t)c->ep_cap * sizeof(double));
		c->ep_L = malloc((size_t)c->ep_cap * sizeof(double));
		if (c->ep_t == NULL || c->ep_L == NULL) {
			rc = gb_error_set(err, GB_ENOMEM, "", "out of memory for the tangent");
			goto out;
		}
	}
	r->opts = s->ode;
	if (c->delay)
		r->opts.hmax = r->opts.hmax > 0 ? fmin(r->opts.hmax, st->delay) : st->delay;
	r->sys.f = ctl_rhs;
	r->sys.dim = (size_t)c->n;
	r->sys.params = c;
	r->ode = gb_ode_new(s->method, &r->sys, &r->opts, err);
	if (r->ode == NULL) {
		rc = err ? err->code : GB_ENOMEM;
		goto out;
	}
	if (c->delay) {
		double span = st->kind == GB_CONTROL_BANG_BANG ? GB_CONTROL_RELAY_DEPTH + 1.0
							       : (double)c->nterms;

		c->hist = gb_history_new((size_t)c->n, span * st->delay, 0, phi_const,
					 r, err);
		if (c->hist == NULL) {
			rc = err ? err->code : GB_ENOMEM;
			goto out;
		}
	}
	memcpy(r->z, r->z0, (size_t)c->n * sizeof(double));
	if (r->t_on == 0) {
		rc = switch_on(r);
		if (rc != GB_OK)
			goto out;
	}
	rc = gb_ode_reset(r->ode, 0, r->z);
	if (rc != GB_OK) {
		gb_error_set(err, rc, "initial", "the right-hand side is not finite");
		goto out;
	}
	if (c->w_on && r->j_r == 0) {       /* switched on at tau = 0: its first stop */
		rc = renorm_stop(r, 0);
		if (rc != GB_OK) {
			fail(err, rc, r, "the tangent at switch-on");
			goto out;
		}
	}
	{                                   /* tau = 0: a section time, maybe a sample */
		int zchg = 0;

		at_section(r, &zchg);
		if (zchg) {
			rc = gb_ode_set_state(r->ode, r->z);
			if (rc != GB_OK)
				goto out;
		}
		rc = samples(r, 0, 0);
		if (rc != GB_OK)
			goto out;
	}
	while (gb_ode_t(r->ode) < r->t_end && !at(gb_ode_t(r->ode), r->t_end)) {
		double a = gb_ode_t(r->ode), stop = next_stop(r), b;

		memcpy(r->zb, gb_ode_x(r->ode), (size_t)c->n * sizeof(double));
		rc = gb_ode_step(r->ode, stop);
		if (rc != GB_OK) {
			fail(err, rc, r, st->kind == GB_CONTROL_BANG_BANG
			     ? "integration failed (a relay that chatters: more switches than steps "
			       "can follow; a larger threshold or gain)" : "integration failed");
			goto out;
		}
		b = gb_ode_t(r->ode);
		if (c->on && st->kind == GB_CONTROL_BANG_BANG && !at(b, r->ev_t)) {
			double tc;
			int nm = 0, nm2 = 0;

			if (relay_scan(r, a, b, &tc, &nm, &nm2) != 0) {
				rc = gb_error_set(err, GB_EINTERNAL, "", "relay: history failed");
				goto out;
			}
			if (tc < b && tc - a <= fmax(2 * GB_CONTROL_EVENT_TOL, 1e-13 * fabs(a))) {
				/* the switch is at the step's start (a step to it would
				 * underflow): take the step again in the new mode */
				int zc = 0;

				rc = relay_switch(r, a, r->zb, nm, nm2, &zc);
				if (rc == GB_OK)
					rc = gb_ode_reset(r->ode, a, r->zb);
				if (rc != GB_OK)
					goto out;
				r->res->events++;
				rc = gb_ode_refresh(r->ode);
				if (rc != GB_OK)
					goto out;
				continue;
			}
			if (tc < b) {           /* take the step again, up to the switch */
				r->ev_t = tc;
				r->ev_mode = nm;
				r->ev_mode2 = nm2;
				r->res->events++;
				rc = gb_ode_reset(r->ode, a, r->zb);
				if (rc != GB_OK)
					goto out;
				continue;
			}
			if (tc == b) {          /* the switch is the step's end */
				r->ev_t = b;
				r->ev_mode = nm;
				r->ev_mode2 = nm2;
				r->res->events++;
			}
		}
		if (c->hist != NULL) {
			rc = gb_history_push(c->hist, r->ode);
			if (rc == GB_ESTEP && st->kind == GB_CONTROL_BANG_BANG) {
				/* a relay that chatters: steps ever shorter */
				rc = gb_error_set(err, GB_EINVAL, "strategy/threshold", "the relay "
						  "chatters at tau = %.17g: the history of the last "
						  "%.6g tau holds %zu steps (%.3g tau each on average), more "
						  "than the %.0f MiB it may take; a larger threshold or "
						  "a smaller gain%s", b, (GB_CONTROL_RELAY_DEPTH + 1.0) *
						  st->delay, gb_history_count(c->hist),
						  (GB_CONTROL_RELAY_DEPTH + 1.0) * st->delay /
						  (double)gb_history_count(c->hist),
						  GB_HISTORY_BYTES_MAX / (1024.0 * 1024),
						  st->rates ? " (or law relay)" : "");
				goto out;
			}
			if (rc != GB_OK) {
				gb_error_set(err, rc, "", "the history failed at tau = %.17g%s", b,
					     rc == GB_ESTEP ? ": its steps would take more than "
					     "GB_HISTORY_BYTES_MAX (steps too short for the delay's span)"
					     : "");
				goto out;
			}
		}
		r->steps++;
		if (c->on && c->mode != 0)
			r->on_time += b - a;
		if (c->on && st->kind == GB_CONTROL_ADAPTIVE) {
			double mu = gb_ode_x(r->ode)[3];

			r->mu_sum += 0.5 * (r->zb[3] + mu) * (b - a);
			r->mu_min = fmin(r->mu_min, mu);
			r->mu_max = fmax(r->mu_max, mu);
		}
		track(r, b, gb_ode_x(r->ode));
		track_step(r, a, b);
		rc = samples(r, a, b);
		if (rc != GB_OK) {
			gb_error_set(err, rc, "", "dense output failed at tau = %.17g", b);
			goto out;
		}
		if (c->hist_bad) {
			rc = gb_error_set(err, GB_EINTERNAL, "", "a delayed time was not in the "
					  "history at tau = %.17g", b);
			goto out;
		}
		rc = at_stops(r, b);
		if (rc == GB_ECANCELED) {
			gb_error_set(err, rc, "", "cancelled");
			goto out;
		}
		if (rc != GB_OK) {
			fail(err, rc, r, "a stop failed");
			goto out;
		}
		if (poll(r, b)) {
			rc = gb_error_set(err, GB_ECANCELED, "", "cancelled");
			goto out;
		}
	}
	{
		long k, k0 = s->periods - r->L;
		double ss = 0, mx = 0;

		for (k = k0; k < s->periods; k++) {
			ss += res->effort_rms[k] * res->effort_rms[k];
			mx = fmax(mx, res->effort_max[k]);
		}
		res->effort_rms_last = sqrt(ss / (double)r->L);
		res->effort_max_last = mx;
		res->last_periods = r->L;
	}
	gb_control_settle(s, res, r->n_on - s->transient_periods >= 0
				  ? r->n_on - s->transient_periods : 0);
	if (c->has_w) {
		gb_lyapunov_result lr;

		memset(&lr, 0, sizeof lr);
		gb_lya_acc_result(&r->acc, (double)E * c->T, &lr);
		res->has_exponent = 1;
		res->exponent = lr.exponents[0];
		res->exponent_error = lr.error[0];
		res->exponent_bias = lr.bias[0];
		/* the sort put the unused zeros first when the exponent is negative */
		if (lr.exponents[0] == 0 && (lr.exponents[1] != 0 || lr.exponents[2] != 0)) {
			int i;

			for (i = 0; i < 3; i++)
				if (lr.exponents[i] != 0) {
					res->exponent = lr.exponents[i];
					res->exponent_error = lr.error[i];
					res->exponent_bias = lr.bias[i];
				}
		}
		res->renormalize = r->dt_r;
	}
	if (st->kind == GB_CONTROL_ADAPTIVE) {
		res->mu_star = r->mu_mean;
		res->mu_drift = r->mu_mean - r->mu_mean_prev;
		res->mu_end = gb_ode_x(r->ode)[3];
	}
	memcpy(res->end, gb_ode_x(r->ode), 3 * sizeof(double));
	res->stats = *gb_ode_get_stats(r->ode);
	rc = GB_OK;
out:
	if (r != NULL) {
		gb_ode_free(r->ode);
		gb_history_free(c->hist);
		free(c->ep_t);
		free(c->ep_L);
		free(c->sw_t);
		free(r);
	}
	if (rc != GB_OK)
		gb_control_result_clear(res);
	res->wall_s = now_s() - wall0;
	return rc;
}

void gb_control_result_clear(gb_control_result *res)
{
	if (res == NULL)
		return;
	free(res->section_t);
	free(res->section_x);
	free(res->t);
	free(res->x);
	free(res->u);
	free(res->mu);
	free(res->effort_rms);
	free(res->effort_max);
	free(res->switching);
	memset(res, 0, sizeof *res);
}
