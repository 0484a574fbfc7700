/*
 * shooting.h: periodic orbits of period q T by Newton's method on the q-th iterate of the
 * stroboscopic map, the independent check of harmonic balance (core/ihb.h) and a method
 * of its own.
 *
 *   P(x) = the flow over q T from the section time t0 (a multiple of T plus an optional
 *   shift, a section phase), and
 *   F(x) = P(x) - x - (0, 2 pi w, 0) = 0,   DF = Phi(t0 + q T, t0) - I,
 *
 * with w the winding: whole turns of beta per q T (0 for oscillations, +-1, ... for
 * rotating orbits), given or inferred from the first image of the guess. The Jacobian
 * comes from the variational equations (core/variational.h) on the same steps as the
 * state, so Newton converges quadratically and does not need the orbit to be stable.
 * A step that does not decrease |F| is halved (at most GB_SHOOTING_HALVINGS times), so
 * a guess from a nearby attractor or a neighbouring parameter value is enough.
 *
 * The guess's beta is first reduced into [-pi, pi] (the flow is 2 pi-periodic in beta).
 *
 * Convergence: max-norm of the Newton step |dx| <= tol. The returned orbit's state is the
 * last iterate, with its closing residual |F| and monodromy evaluated there; its
 * multipliers are the eigenvalues of that monodromy (the small ones of a strongly
 * contracting orbit resolved only to about eps |mu_1|, as in core/floquet.h).
 *
 * Thread-safety: no shared state; distinct calls are independent.
 */
#ifndef GB_SHOOTING_H
#define GB_SHOOTING_H

#include "core/model.h"
#include "core/ode.h"
#include "core/status.h"
#include "core/torque.h"

#define GB_SHOOTING_Q_MAX 64       /* largest period multiple */
#define GB_SHOOTING_ITER_MAX 200   /* largest max_iter */
#define GB_SHOOTING_HALVINGS 12    /* step halvings per iteration */

typedef struct gb_shooting_spec {
	gb_model model;                 /* parameters (checked) */
	int q;                          /* period q T, 1..GB_SHOOTING_Q_MAX */
	long t0_periods;                /* section time t0 = t0_periods T + t0_shift */
	double t0_shift;                /* a section phase (0: none), |t0_shift| <= 1e6 */
	double guess[3];                /* start of Newton at t0 */
	int winding_given;              /* 1: use winding, 0: infer it from P(guess) */
	long winding;                   /* turns of beta per q T (when given) */
	double tol;                     /* on the max-norm of the Newton step, > 0 */
	int max_iter;                   /* Newton iterations, 1..GB_SHOOTING_ITER_MAX */
	const gb_stepper_type *method;  /* integration method of the variational equations */
	gb_ode_opts ode;                /* its tolerances */
	gb_torque torque;               /* open-loop torque (zeroed: none); it must repeat
					 * with period q T from t0 on (gb_shooting_torque_fits) */
} gb_shooting_spec;

typedef struct gb_shooting_result {
	int q;                          /* as asked */
	double *section;                /* 3 q states at t0 + n T, n = 0..q-1, beta as
					 * integrated (not wrapped) */
	long winding;                   /* used (given or inferred) */
	double monodromy[9];            /* Phi(t0 + q T, t0) at the returned state, row-major */
	double mult[3][2];              /* its eigenvalues [re, im], by modulus, largest
					 * first */
	int stable;                     /* 1 when every |mu| < 1 */
	int iterations;                 /* Newton steps taken */
	double residual;                /* max-norm of F at the returned state */
	double step;                    /* max-norm of the last Newton step */
	double history[GB_SHOOTING_ITER_MAX + 1];  /* |F| at each iterate, 0..iterations */
	gb_ode_stats stats;             /* integration cost over every evaluation */
	double wall_s;                  /* wall time */
} gb_shooting_result;

/*
 * Run Newton. Fills a caller-owned result (free with gb_shooting_result_clear, also after
 * a failure). Returns GB_OK; GB_EINVAL with err->field for a bad spec; GB_ENOCONV when
 * max_iter steps did not reach tol or the Newton matrix is singular (the result then holds
 * the last iterate); GB_ESTEP / GB_ENONFINITE for an integration failure; GB_ECANCELED;
 * GB_ENOMEM. progress is called once per iteration and inside each evaluation of the map.
 */
gb_status gb_shooting_run(const gb_shooting_spec *s, gb_progress_fn progress, void *ctx,
			  gb_shooting_result *res, gb_error *err);
void gb_shooting_result_clear(gb_shooting_result *res);

/*
 * One evaluation of the map: integrate the state and its fundamental matrix from
 * (t0, x0) over q periods of m. section (3 q, may be NULL) receives the states at
 * t0 + n T, n = 0..q-1; x_end the state at t0 + q T; phi (9, may be NULL) the
 * fundamental matrix there. stats (may be NULL) is increased by the cost. progress (may
 * be NULL) gets the fraction of the q periods done every GB_SHOOTING_CHECK_STEPS steps
 * and at each period. Returns GB_OK, GB_ESTEP, GB_ENONFINITE, GB_ENOMEM, GB_ECANCELED
 * (with err filled).
 */
#define GB_SHOOTING_CHECK_STEPS 64   /* steps between two calls of progress (< 1 ms) */
gb_status gb_shooting_map(const gb_model *m, const gb_stepper_type *method,
			  const gb_ode_opts *opts, double t0, const double x0[3], int q,
			  double *section, double x_end[3], double phi[9], gb_ode_stats *stats,
			  gb_progress_fn progress, void *ctx, gb_error *err);

/*
 * The same with the open-loop torque (NULL: none). The integration stops on every
 * switch of the torque (core/torque.h) and restarts the step there, so no step
 * straddles a discontinuity of a square wave or of the switch-on.
 */
gb_status gb_shooting_map_torque(const gb_model *m, const gb_torque *torque,
				 const gb_stepper_type *method, const gb_ode_opts *opts,
				 double t0, const double x0[3], int q, double *section,
				 double x_end[3], double phi[9], gb_ode_stats *stats,
				 gb_progress_fn progress, void *ctx, gb_error *err);

/*
 * One step of ode towards t1 that stops on the torque's next switch *t_switch (piece
 * *piece): there the piece advances, *t_switch moves to the one after, and the stepper
 * restarts (gb_ode_refresh: its derivative cache holds the old piece's torque). A switch
 * within GB_SHOOTING_SLIVER |t1| of t1 (a square wave's switch on a section time, each
 * computed its own way) is taken at t1: stopping at both would leave a step too short
 * for the integrator (GB_ESTEP), and the torque moves by a negligible time. Returns as
 * gb_ode_step.
 */
#define GB_SHOOTING_SLIVER 1e-12
gb_status gb_shooting_step(gb_ode *ode, const gb_torque *torque, long *piece,
			   double *t_switch, double t1);

/*
 * Whether the torque repeats with period P (> 0) from t0 on, so that the flow over P
 * from t0 is a map of a periodic system: none; else t_on <= t0 and: constant; periodic
 * with |omega| P / (2 pi) a whole number (within GB_SHOOTING_TORQUE_RATIO_TOL of it,
 * relative; omega = 0 is the zero torque); square with frequency P a whole number
 * (same tolerance). GB_OK, or
 * GB_EINVAL with err->field "torque/..." and a message saying why. *harmonic (may be
 * NULL) gets that whole number (the torque's cycles per P; 0 for a constant).
 */
#define GB_SHOOTING_TORQUE_RATIO_TOL 1e-12
gb_status gb_shooting_torque_fits(const gb_torque *torque, double P, double t0,
				  long *harmonic, gb_error *err);

/*
 * The orbit from (0, x0) sampled at n equally spaced times tau_k = k q T / (n - 1),
 * k = 0..n-1 (n >= 2), into out (3 n; steps land on every sample). progress and the
 * returns as gb_shooting_map.
 */
gb_status gb_shooting_orbit(const gb_model *m, const gb_stepper_type *method,
			    const gb_ode_opts *opts, const double x0[3], int q, int n, double *out,
			    gb_progress_fn progress, void *ctx, gb_error *err);

/* The same with the open-loop torque (NULL: none), stopping on its switches. */
gb_status gb_shooting_orbit_torque(const gb_model *m, const gb_torque *torque,
				   const gb_stepper_type *method, const gb_ode_opts *opts,
				   const double x0[3], int q, int n, double *out,
				   gb_progress_fn progress, void *ctx, gb_error *err);

/*
 * The minimal period of q section states x_n at t0 + n T (3 q values, beta unwrapped), in
 * T: the smallest divisor d of q with |x_(n+d) - x_n| <= tol (max-norm, beta modulo
 * 2 pi) for every n < q - d; q when no divisor makes them repeat. A q T solution whose
 * minimal period d is below q is the d T orbit traversed q / d times.
 */
#define GB_PERIOD_TOL 1e-6         /* the distance under which section states repeat */
int gb_shooting_min_period(const double *section, int q, double tol);

/*
 * gb_shooting_run, made to return an orbit of minimal period q T: when Newton lands on a
 * shorter orbit (minimal period d < q, gb_shooting_min_period with GB_PERIOD_TOL; a q T orbit
 * born at a period doubling lies along an eigenvector of the shorter one), Newton is
 * restarted from that orbit's state displaced along each real eigenvector of its
 * monodromy (largest multiplier first, both signs, by 0.02 and 0.1 of the state's
 * scale) until one lands on an orbit of minimal period q. *period gets the minimal
 * period of the orbit returned; *tries the Newton runs. Returns as gb_shooting_run, and
 * GB_ENOCONV (err->field "initial") when every restart found a shorter orbit (the result
 * then holds the first one).
 */
gb_status gb_shooting_run_minimal(const gb_shooting_spec *s, gb_progress_fn progress,
				  void *ctx, gb_shooting_result *res, int *period, int *tries,
				  gb_error *err);

/* Eigenvalues of a real 3x3 matrix, by modulus, largest first. GB_OK or GB_ENOCONV. */
gb_status gb_shooting_eigen3(const double a[9], double mult[3][2]);

/*
 * A unit null vector of Phi - mu I (3 x 3, row-major; mu a real eigenvalue of Phi, so
 * the matrix has rank 2): the largest cross product of two of its rows. (1, 0, 0) when
 * every cross product vanishes.
 */
void gb_shooting_nullvec(const double phi[9], double mu, double v[3]);

#endif
