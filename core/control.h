/*
 * control.h: chaos control (the paper's sections 8-13, CONTROL.md): one controlled run
 * of the model under one strategy, with what the control kind reports on it.
 *
 * The strategies, and where they act. A control signal u(tau) (a generalised torque)
 * enters through a channel (gb_control_channel):
 *   BETA   a torque on the beta axis: v += J11 u (MODEL.md's v; so u = -m),
 *   ALPHA  a torque on the alpha axis: u_alpha += J11 u (MODEL.md's u),
 *   X1, X3 added to x1' or x3' directly (the paper's bang-bang form, eq. 24 ff.).
 *   CONSTANT_TORQUE  m = value for tau >= t_on (section 8; MODEL.md's m, entering as
 *                    v -= J11 m: the torque runs' sign, not the channel's).
 *   PERIODIC_TORQUE  m = amplitude sin(omega tau + phase) for tau >= t_on (section 9).
 *   DITHER           a square wave d(tau) = +-amplitude, `frequency` cycles per tau unit,
 *                    + first from t_on (section 10): where = NONLINEARITY puts it inside
 *                    the gravity term, J11 g sin(beta + d) (the averaged system has
 *                    J11 g cos(amplitude) sin beta); where = TORQUE adds it as m = d.
 *                    Every half period is a stop of the integrator (no step straddles a
 *                    switch): cost >= 2 frequency steps per tau unit, so a dither of
 *                    2000 cycles per tau over one forcing period (T = 52.4) is 2e5 steps.
 *                    averaged = 1 replaces the dither by its average (the reference).
 *   DELAYED_FEEDBACK F(tau) = K [y(tau - tau_d) - y(tau)] + R F(tau - tau_d) from t_on
 *                    (Pyragas; R > 0: Socolar's extended form), y = x[output], u = F on
 *                    the channel; F = 0 before t_on. Unrolled,
 *                    F(tau) = K sum_k R^k [y(tau - (k+1) tau_d) - y(tau - k tau_d)] over
 *                    k >= 0 with tau - k tau_d >= t_on, cut where R^k < 1e-16 (R <=
 *                    GB_CONTROL_MEMORY_MAX = 0.9: at most 350 terms).
 *   ADAPTIVE         mu' = epsilon G(y - target), y = x[output], from t_on, mu one of
 *                    gamma, k1, k2 (starting at the model's value); G(s) = s, s|s|,
 *                    sgn(s) sqrt|s|, sin s, s (1 - s) (the paper's y, y^2, y^(1/2),
 *                    sin y, y (1 - y), the first three made odd so that an error of
 *                    either sign moves mu back). sampled = 1: the discrete law, mu += T
 *                    epsilon G(y(nT) - target) at each section time (mu then constant on
 *                    each period). sampled = 0: the continuous law on the period's
 *                    mean, mu' = epsilon G(ybar_n - target) on [nT, (n+1)T], ybar_n the
 *                    mean of y over [(n-1)T, nT] (the state integrates I' = y, and at
 *                    each section time h = I / T is held and I starts again; before the
 *                    first full period h = target); y = beta: the error modulo 2 pi into
 *                    [-pi, pi]. mu is continuous, piecewise linear, and constant once
 *                    the orbit reached has mean target (the law on the instantaneous
 *                    y(tau) never settled: y's ripple over the period kept mu moving,
 *                    by 0.004 .. 0.012 a period). The mean of alpha_dot vanishes on every
 *                    periodic orbit when k1 > 0, that of beta_dot counts the turns of
 *                    beta: beta is the output for this law. u is mu - mu(0). Both laws
 *                    are checked (test_control).
 *   BANG_BANG        e = y(tau) - y(tau - tau_d) (tau_d = T for the paper), y = x[output];
 *                    a relay on a dead zone with hysteresis: on when |e| rises to
 *                    threshold delta, off (u = 0) when |e| falls to release delta
 *                    (release in [0, 1), 0: 0.5; without hysteresis a relay on a dead
 *                    zone chatters in a sliding mode). While on:
 *                    rates = 0: u = -K sgn(e) on the channel (the plain relay);
 *                    rates = 1: the paper's V = e^2 made to decrease, u = [y'(tau -
 *                      tau_d) - f_y(x) - K sgn(e)] / g_y (f_y the output's rate
 *                      without control, g_y its rate per unit u; so y = alpha_dot with
 *                      channel alpha or x1, or beta_dot with beta or x3), so that
 *                      e' = -K sgn(e): the mismatch of the rates is cancelled (the
 *                      paper's K (F1 - x1'(t - T))) and e is driven at rate K into the
 *                      dead zone; u -> 0 on a T-periodic orbit. y'(tau - tau_d) is the
 *                      rate of the history's interpolant (gb_history_eval_rate); the
 *                      system is then a neutral DDE: the switches' echoes (switch +
 *                      k tau_d, k <= GB_CONTROL_RELAY_DEPTH) are stops, and a relay
 *                      that chatters ends the run with GB_ESTEP (gamma 3.077, K 0.2,
 *                      delta 0.1 does; 3.069, K 0.01, delta 1e-3 holds, see
 *                      test_control), or, where its steps shrink until the history
 *                      of the last (GB_CONTROL_RELAY_DEPTH + 1) tau_d would take
 *                      more than GB_HISTORY_BYTES_MAX, with GB_EINVAL at
 *                      strategy/threshold (3.069, K 0.05, delta 1e-3 grew it to 6.4
 *                      GB before the cap; with a 1 GiB cap it stopped at 0.9 GB).
 *                    The switch times are located to 1e-12 tau by bisection on the
 *                    dense output and the history, and are stops.
 *
 * The model's torque (spec torque, MODEL.md's m as every kind takes it in
 * model.torque): part of the model, so it acts in both runs from its own t_on and adds
 * to a torque strategy's m (strategy CONSTANT_TORQUE 0 with torque c from t_on is
 * CONSTANT_TORQUE c); it is no part of u (the effort is the strategy's). A square
 * torque's switches are stops (stops_switch); in a delay system their echoes s + k
 * tau_d are not (the delayed term's kink there is left to the error control).
 *
 * Delay systems (DELAYED_FEEDBACK, BANG_BANG) are integrated as delay differential
 * equations on core/history: hmax <= tau_d; steps land on t_on + k tau_d (k >= 0, the
 * jumps of the derivatives that the switch-on sends down the delay) as on the section
 * times. The run starts at tau = 0 without control, so the history before t_on is the
 * uncontrolled solution; before tau = 0 it is the initial state, constant (asked for
 * only when t_on < tau_d or, with memory, t_on < k tau_d).
 *
 * The largest exponent (exponent = 1), averaged over the last `exponent_periods`
 * controlled periods (0: half of `periods`) after a tangent started at t_on:
 *   TANGENT   the linearised controlled system integrated with the state on the same
 *             steps; for a delay system the tangent has its own history (the delayed
 *             tangent enters through dF), and the renormalisation every `renormalize`
 *             tau (0: T / 16) scales the whole tangent segment: the history keeps
 *             each stretch in its own scale and the delayed values are rescaled by the
 *             logarithms summed since (so the DDE's state, the segment, is renormalised
 *             at once, never the present value alone). The norm renormalised is the RMS
 *             of the tangent at 8 points of [tau - tau_d, tau] (the present only, for
 *             the non-delay strategies).
 *   TWO_TRAJ  a second trajectory at distance d0 = 1e-8 carried in lockstep (its
 *             difference from the first integrated on the same steps and kept in the
 *             same history), renormalised to d0 the same way: the independent method.
 * Error: the standard error of `blocks` (0: 10) block means, and the start-up bias, as in
 * core/lyapunov.h. For adaptive the state is (x, mu): a 4-D tangent. BANG_BANG (the
 * plain relay, rates = 0): the relay's switch times depend on the state (e at the
 * threshold, e from the present and the delayed output), so the field jumps at times
 * a perturbation moves:
 *   TANGENT   at each switch of the relay the tangent jumps by the saltation
 *             w += (f+ - f-) de / e'(t_s-), de = w_y(t_s) - w_y(t_s - tau_d) (the
 *             delayed tangent from the history), e' = y'(t_s) - y'(t_s - tau_d) with
 *             the field before the switch; between switches u is constant (no dF).
 *   TWO_TRAJ  the second trajectory has its own relay (its own mode, its switch times
 *             located like the run's and stops of both), and after a renormalisation
 *             its relay takes the mode it wants at its moved state.
 * (A gamma 3.041 run with tau_d = T / 2 whose relay switches 36 times a period: the
 * two agree to 1e-4, and the tangent without the jumps is off by 0.02, see
 * test_control.) With rates = 1 (u from y'(tau - tau_d): a neutral DDE) there is no
 * exponent (has_exponent = 0).
 *
 * The run: tau from 0 to t_end = t_on + periods T, t_on a multiple of T (the api gives
 * t_on_periods). Section points at tau = nT and `max_points` samples evenly spaced over
 * [transient_periods T, t_end] (by dense output; with the control signal at each). The
 * uncontrolled run the kind shows beside is the same call with kind NONE.
 * Effort per controlled period k (over [t_on + kT, t_on + (k+1)T]): RMS of u (u^2 by
 * 4-point Gauss-Legendre on each step's dense output, so to the dense output's accuracy
 * of u: 2e-12 at the delayed feedback's floor, where u^2 integrated with the state at
 * atol 1e-12 gave 1.5e-10) and max |u| (over the step ends, those nodes and the
 * samples, with a golden-section search about the largest: never below the RMS, whose
 * weights are positive); and both over the last `last_periods`
 * (0: a quarter of periods, at least 1). Settle time: the first section time >= t_on
 * after which every section point is within settle_tol (0: 1e-6) of the one
 * settle_period periods before (0: 1; tau_d / T for delayed feedback), in max-norm with
 * beta modulo 2 pi; settled = 0 when none.
 *
 * Cancel: progress is called at every section time and after any step that ends 5 ms
 * or more after its last call; one step costs at most a few milliseconds (the longest:
 * delayed feedback with memory, 400 terms of the sum per evaluation, about 6 ms), and a
 * located switch at most 60 bisection steps, so a cancel is seen well within 100 ms.
 *
 * Ownership: gb_control_run fills a caller-owned result; gb_control_result_clear frees
 * its arrays (safe on a zeroed or cleared result). Thread-safety: no shared state.
 */
#ifndef GB_CONTROL_H
#define GB_CONTROL_H

#include <stddef.h>

#include "core/batch.h"
#include "core/model.h"
#include "core/ode.h"
#include "core/status.h"
#include "core/torque.h"

typedef enum gb_control_kind {
	GB_CONTROL_NONE = 0,           /* uncontrolled (the run beside) */
	GB_CONTROL_CONSTANT_TORQUE,    /* section 8 */
	GB_CONTROL_PERIODIC_TORQUE,    /* section 9 */
	GB_CONTROL_DITHER,             /* section 10 */
	GB_CONTROL_DELAYED_FEEDBACK,   /* section 11, Pyragas / ETDAS */
	GB_CONTROL_ADAPTIVE,           /* section 12 */
	GB_CONTROL_BANG_BANG           /* section 13 */
} gb_control_kind;

typedef enum gb_control_channel {
	GB_CONTROL_CHANNEL_BETA = 0,   /* torque on the beta axis: v += J11 u */
	GB_CONTROL_CHANNEL_ALPHA,      /* torque on the alpha axis: u_alpha += J11 u */
	GB_CONTROL_CHANNEL_X1,         /* x1' += u */
	GB_CONTROL_CHANNEL_X3          /* x3' += u */
} gb_control_channel;

typedef enum gb_control_dither_where {
	GB_DITHER_NONLINEARITY = 0,    /* sin(beta + d) */
	GB_DITHER_TORQUE               /* m = d */
} gb_control_dither_where;

typedef enum gb_control_param {
	GB_CONTROL_PARAM_GAMMA = 0,
	GB_CONTROL_PARAM_K1,
	GB_CONTROL_PARAM_K2
} gb_control_param;

typedef enum gb_control_g {
	GB_CONTROL_G_LINEAR = 0,       /* s */
	GB_CONTROL_G_SQUARE,           /* s |s| */
	GB_CONTROL_G_SQRT,             /* sgn(s) sqrt |s| */
	GB_CONTROL_G_SIN,              /* sin s */
	GB_CONTROL_G_LOGISTIC          /* s (1 - s) */
} gb_control_g;

typedef enum gb_control_exp_method {
	GB_CONTROL_EXP_TANGENT = 0,    /* linearised system (with its own history) */
	GB_CONTROL_EXP_TWO_TRAJ        /* two trajectories in lockstep */
} gb_control_exp_method;

/* A strategy; the fields a kind does not use are ignored. */
typedef struct gb_control_strategy {
	gb_control_kind kind;          /* which strategy */
	double t_on;                   /* switch-on time, tau; a multiple of T, >= 0 */
	double value;                  /* CONSTANT_TORQUE: m */
	double amplitude;              /* PERIODIC_TORQUE, DITHER: amplitude */
	double omega;                  /* PERIODIC_TORQUE: Omega (> 0) */
	double phase;                  /* PERIODIC_TORQUE: phase, rad */
	double frequency;              /* DITHER: cycles per tau unit (> 0) */
	gb_control_dither_where where; /* DITHER: inside the nonlinearity or a torque */
	int averaged;                  /* DITHER: 1 = the averaged system instead */
	double gain;                   /* DELAYED_FEEDBACK, BANG_BANG: K */
	double delay;                  /* DELAYED_FEEDBACK, BANG_BANG: tau_d, tau units
					* (> 0; the api gives delay_periods T) */
	double memory;                 /* DELAYED_FEEDBACK: R in [0, GB_CONTROL_MEMORY_MAX] */
	int output;                    /* y = x[output], 0..2 (alpha_dot, beta, beta_dot) */
	gb_control_channel channel;    /* DELAYED_FEEDBACK, BANG_BANG: where u acts */
	gb_control_param parameter;    /* ADAPTIVE: mu */
	double epsilon;                /* ADAPTIVE: stiffness of the law */
	gb_control_g G;                /* ADAPTIVE: the function of the error */
	double target;                 /* ADAPTIVE: x_s, the desired value of y */
	int sampled;                   /* ADAPTIVE: 1 = once per period at the section */
	double threshold;              /* BANG_BANG: delta > 0 */
	double release;                /* BANG_BANG: off at release delta, [0, 1); 0: 0.5 */
	int rates;                     /* BANG_BANG: 1 = the paper's law (rates cancelled),
					* 0 = the plain relay u = -K sgn(e) */
} gb_control_strategy;

typedef struct gb_control_spec {
	gb_model model;                 /* parameters (checked) */
	double initial[3];              /* state at tau = 0 */
	gb_control_strategy strategy;   /* the control */
	gb_torque torque;               /* the model's open-loop torque m(tau) (core/torque.h;
					 * GB_TORQUE_NONE: none): part of the model in both
					 * runs, added to a torque strategy's m; not in u */
	long periods;                   /* controlled periods after t_on, >= 1 */
	long transient_periods;         /* output (section, samples) from this period on,
					 * 0 <= transient_periods T <= t_end */
	size_t max_points;              /* time history samples, 0 (none) or >= 2 */
	long last_periods;              /* the effort's tail (0: periods / 4, >= 1) */
	double settle_tol;              /* settle test distance (0: 1e-6) */
	int settle_period;              /* settle test lag in periods (0: see above) */
	int exponent;                   /* 1: the largest exponent of the controlled run */
	gb_control_exp_method exp_method; /* how */
	long exponent_periods;          /* averaged over the last ones (0: periods / 2) */
	double renormalize;             /* tangent renormalisation interval (0: T / 16;
					 * rounded so that T is a multiple) */
	int blocks;                     /* blocks of the error (0: 10) */
	const gb_stepper_type *method;  /* integration method (dense output needed for
					 * the delay systems: dopri5, dop853, ...) */
	gb_ode_opts ode;                /* its tolerances; hmax is lowered to tau_d */
} gb_control_spec;

typedef struct gb_control_result {
	size_t n_section;         /* section points */
	double *section_t;        /* their times nT */
	double *section_x;        /* 3 n_section states, beta not wrapped */
	size_t n;                 /* time history samples */
	double *t;                /* n times */
	double *x;                /* 3 n states */
	double *u;                /* n values of the control signal u (torque m for the
				   * torques, d for dither, F for the feedbacks, mu - mu0 for
				   * adaptive) */
	double *mu;               /* ADAPTIVE: n values of mu (NULL otherwise) */
	long n_periods;           /* controlled periods (= periods) */
	double *effort_rms;       /* n_periods RMS of u, one per controlled period */
	double *effort_max;       /* n_periods max |u| */
	double *switching;        /* BANG_BANG: n_periods fractions of time with u != 0
				   * (NULL otherwise) */
	double effort_rms_last;   /* RMS of u over the last last_periods periods */
	double effort_max_last;   /* max |u| over them */
	long last_periods;        /* the tail used */
	double e_max_last;        /* BANG_BANG: max |e| over the step ends and samples of
				   * the last periods (e = y - y(tau - tau_d)) */
	int settled;              /* 1 when the settle test passed */
	double settle_time;       /* the first section time from which it holds (NAN: not) */
	double mu_star;           /* ADAPTIVE: mean of mu over the last period */
	double mu_ripple;         /* ADAPTIVE: max - min of mu over the last period */
	double mu_drift;          /* ADAPTIVE: mean over the last period minus over the one
				   * before (how far from settled) */
	int has_exponent;         /* the exponent was computed */
	double exponent;          /* largest exponent per tau unit */
	double exponent_error;    /* standard error of the block means */
	double exponent_bias;     /* start-up bias estimate (lyapunov.h) */
	double renormalize;       /* the interval used */
	double end[3];            /* state at t_end */
	double mu_end;            /* ADAPTIVE: mu at t_end */
	unsigned long stops_delay;    /* steps landed on t_on + k tau_d */
	unsigned long stops_switch;   /* dither, relay or square-torque switches stepped onto */
	unsigned long events;         /* relay switch times located */
	unsigned long renormalizations; /* tangent renormalisations */
	gb_ode_stats stats;       /* steps, RHS evaluations, local errors */
	double wall_s;            /* wall time */
} gb_control_result;

/* Defaults and limits used by parsers. */
#define GB_CONTROL_MEMORY_EPS 1e-16      /* the ETDAS sum is cut where R^k is below */
#define GB_CONTROL_MEMORY_TERMS_MAX 400  /* and at most this many terms */
#define GB_CONTROL_MEMORY_MAX 0.9        /* largest R: 0.9^400 = 5e-19, so the cut is
					  * always the 1e-16 one (at R = 0.99 the 400
					  * terms would leave 0.018 of the sum out) */
#define GB_CONTROL_TWO_TRAJ_D0 1e-8      /* distance of the second trajectory */
#define GB_CONTROL_EVENT_TOL 1e-12       /* relay switch times, tau */
#define GB_CONTROL_RELAY_DEPTH 16        /* echoes of a relay switch that are stops */

/*
 * Check a spec: GB_OK or GB_EINVAL with err->field ("strategy/gain", "periods", ...).
 * Pure.
 */
gb_status gb_control_check(const gb_control_spec *s, gb_error *err);

/*
 * Run. Returns GB_OK; GB_EINVAL with err->field for a bad spec; GB_ECANCELED when
 * progress (called with the fraction of t_end done) returned non-zero; GB_ESTEP or
 * GB_ENONFINITE when the integration failed; GB_ENOMEM. On failure the result holds
 * nothing to free.
 */
gb_status gb_control_run(const gb_control_spec *s, gb_progress_fn progress, void *ctx,
			 gb_control_result *res, gb_error *err);

void gb_control_result_clear(gb_control_result *res);

/*
 * The rows of an open-loop scan in lockstep (control_batch.c): constant torque,
 * periodic torque, dither (as a torque or inside the nonlinearity, the wave or
 * averaged; the L specs of one strategy and one where), with the tangent exponent, no
 * time history, no model torque (spec torque: a lane carries one torque, the
 * strategy's), dop853 with rtol and atol only (gb_control_batch_supported says 1),
 * the L specs differing in the strategy's parameters (and model, start) only. Each
 * spec's row is a lane of one batched tangent run (batch_tangent.h, path isa; AUTO the
 * widest; *used, when not NULL, gets the path run): the same stops as the scalar run's
 * tangent (t_on, every renormalisation, the square wave's switches; the dither inside
 * as gb_control_run's field has it, batch_tangent.h), the full tangent
 * frame where gb_control_run carries one vector, the effort in closed form (exact,
 * where the scalar run integrates it to its tolerance). So a row's exponent agrees
 * with gb_control_run's within the statistical errors, its section points to the
 * integrator's tolerance while the trajectory is not chaotic; a row depends on its own
 * spec alone, never on the other lanes. res[0 .. L-1] as gb_control_run fills it
 * (wall_s the batch's shared out). Returns as gb_control_run, GB_EINVAL too for a spec
 * the batch does not take; on failure nothing to free.
 */
int gb_control_batch_supported(const gb_control_spec *s);
gb_status gb_control_batch_run(const gb_control_spec *specs, size_t L, gb_batch_isa isa,
			       gb_progress_fn progress, void *ctx, gb_control_result *res,
			       gb_batch_isa *used, gb_error *err);

/* G(s) of the adaptive law. Pure. */
double gb_control_g_eval(gb_control_g G, double s);

#endif
