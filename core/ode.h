/*
 * ode.h: one interface for every integration method, and the driver that steps it.
 *
 * A method is a const gb_stepper_type (a table of functions, one file per method, after
 * GSL's odeiv2): alloc makes all workspace, so a step never allocates. The driver
 * gb_ode owns one stepper, adapts the step size when the method has an error estimate,
 * lands exactly on the stop time it is given (section times tau = n T, forcing
 * discontinuities), counts RHS evaluations and steps, and offers dense output on the
 * last step for sampling between steps.
 *
 * The right-hand side returns 0 on success, > 0 when the step should be retried with a
 * smaller h (for example a non-finite value), < 0 to abort.
 *
 * Thread-safety: a gb_ode is used by one thread at a time; distinct ones are independent.
 */
#ifndef GB_ODE_H
#define GB_ODE_H

#include <stddef.h>

#include "core/status.h"

typedef int (*gb_rhs_fn)(double t, const double *x, double *dxdt, void *params);

/*
 * Jacobian of the right-hand side: dfdx row-major (dfdx[i * dim + j] = d f_i / d x_j) and
 * dfdt = d f / d t. Same return convention as gb_rhs_fn.
 */
typedef int (*gb_jac_fn)(double t, const double *x, double *dfdx, double *dfdt, void *params);

/*
 * Taylor coefficients of the solution through (t, x) up to `order`: coef[k * dim + i] =
 * x_i^(k)(t) / k!, k = 0..order (coef[i] = x[i]). Same return convention as gb_rhs_fn.
 */
typedef int (*gb_series_fn)(double t, const double *x, int order, double *coef, void *params);

typedef struct gb_ode_system {
	gb_rhs_fn f;      /* right-hand side */
	size_t dim;       /* dimension of x */
	void *params;     /* passed to f and jac, borrowed */
	gb_jac_fn jac;    /* Jacobian, NULL when not available (implicit methods then use
			   * finite differences) */
	gb_series_fn series; /* Taylor coefficients, NULL when not available (the taylor
			      * method needs them) */
} gb_ode_system;

typedef struct gb_ode_opts {
	double rtol;            /* relative tolerance (adaptive methods) */
	double atol;            /* absolute tolerance (adaptive methods) */
	double h;               /* fixed step (non-adaptive), first trial step (adaptive; 0: automatic) */
	double hmax;            /* largest step, 0 for none */
	unsigned long max_steps;/* cap on attempted steps over the driver's life, 0 for none */
} gb_ode_opts;

typedef struct gb_stepper_type {
	const char *name;   /* as selected in job specs: "rk4", "dopri5", ... */
	int order;          /* order of the propagated solution */
	int adaptive;       /* 1 when the driver controls the step with xerr */
	int fsal;           /* 1 when dxdt_out is a by-product of the step */
	int dense_order;    /* order of the dense output, 0 when none */
	/* Workspace for a system of dimension dim; NULL on allocation failure. */
	void *(*alloc)(size_t dim, const gb_ode_opts *opts);
	/*
	 * One step of size h from (t, x): on success (0) x holds the new state, xerr a
	 * local error estimate (every method fills it: the embedded pair's difference, or
	 * for a method without one a cheap companion estimate, documented in its file),
	 * dxdt_out f(t + h, x_new). dxdt_in is f(t, x).
	 * *nfe is increased by the RHS evaluations made. On failure x is unchanged and the
	 * return value is the RHS's.
	 */
	int (*apply)(void *state, const gb_ode_system *sys, double t, double h, double *x,
		     double *xerr, const double *dxdt_in, double *dxdt_out, unsigned long *nfe);
	/*
	 * Dense output on the last successful step, theta in [0, 1] (0: its start, 1: its
	 * end), into xout. Methods without their own dense output use cubic Hermite
	 * interpolation from the end values and derivatives (the driver does this).
	 */
	void (*dense)(const void *state, double theta, double *xout);
	void (*reset)(void *state);
	void (*free)(void *state);
	/*
	 * Optional (NULL when apply already leaves the dense data ready): make the dense
	 * output of the last accepted step, which may cost extra RHS evaluations (counted in
	 * *nfe). The driver calls it at most once per step, and only when dense output is
	 * asked for. x_new and dxdt_new are the step's end values. Returns the RHS's status.
	 */
	int (*prepare_dense)(void *state, const gb_ode_system *sys, double t, double h,
			     const double *x_new, const double *dxdt_new, unsigned long *nfe);
	/*
	 * Optional (NULL: sqrt(1/n sum (xerr_i / sk_i)^2)): the method's own error norm of
	 * the last attempted step, given the weights sk_i = atol + rtol max(|x0_i|, |x1_i|).
	 */
	double (*err_norm)(const void *state, const double *sk, size_t n);
	/*
	 * Optional: a method that controls its own steps (a library's evolve loop, a
	 * multistep method). When set, the driver calls it instead of apply: take one
	 * accepted step from *t towards t_stop, never past it (ending exactly on t_stop when
	 * it gets there), with *h the trial step in and the next one out; x updated, xerr the
	 * local error estimate of the step; *nfe and *rejected increased. Dense output is
	 * then the method's own when dense is set (data of the last step, prepare_dense
	 * NULL), else the driver's cubic Hermite interpolant. Returns 0, > 0 when the method failed
	 * (step size underflow, non-finite values), < 0 for a fatal RHS failure.
	 */
	int (*evolve)(void *state, const gb_ode_system *sys, double *t, double t_stop,
		      double *x, double *xerr, double *h, unsigned long *nfe,
		      unsigned long *rejected);
	/*
	 * Optional stiffness test: h |lambda| estimated on the last step; a value above
	 * stiff_limit (the stability boundary of the method on the negative real axis)
	 * means the step size was set by stability rather than accuracy.
	 */
	double (*stiffness)(const void *state);
	double stiff_limit;
	int needs_series;   /* 1 when the method needs sys->series (gb_ode_new checks) */
	/*
	 * Optional (NULL: order is the order for any options): the order the method uses
	 * with these options, for a method whose order follows the tolerance. Pure.
	 */
	int (*order_for)(const gb_ode_opts *opts);
	/*
	 * 1 when the method carries nothing from one step to the next but what the driver
	 * holds (state, f, step size, controller): a driver can then be saved between steps
	 * and restored (gb_ode_snap_get, gb_ode_snap_set) to go on bit for bit. 0 for GSL's
	 * methods (their evolve and control objects, a multistep history).
	 */
	int restorable;
} gb_stepper_type;

extern const gb_stepper_type gb_stepper_rk4;
extern const gb_stepper_type gb_stepper_dopri5;
extern const gb_stepper_type gb_stepper_dop853;
/* Taylor series of adaptive order and step from sys->series (taylor.c). */
extern const gb_stepper_type gb_stepper_taylor;
/* GSL's odeiv2 methods, run by GSL's own control and evolve loop (gsl_steppers.c). */
extern const gb_stepper_type gb_stepper_rk8pd;
extern const gb_stepper_type gb_stepper_rkf45;
extern const gb_stepper_type gb_stepper_rkck;
extern const gb_stepper_type gb_stepper_msadams;
extern const gb_stepper_type gb_stepper_msbdf;

/*
 * The order type propagates with options opts: type->order_for(opts) when the method
 * sets it (taylor: from rtol), else type->order. Pure, thread-safe.
 */
int gb_stepper_order(const gb_stepper_type *type, const gb_ode_opts *opts);

/* The stepper with that name, or NULL. */
const gb_stepper_type *gb_stepper_find(const char *name);
/* Names of all steppers, NULL-terminated, for messages and the OpenAPI document. */
extern const char *const gb_stepper_names[];


typedef struct gb_ode_stats {
	unsigned long nfe;        /* RHS evaluations */
	unsigned long accepted;   /* accepted steps */
	unsigned long rejected;   /* rejected steps (error too large or RHS asked to retry) */
	double h_min;             /* smallest accepted step */
	double h_max;             /* largest accepted step */
	double err_sum;           /* sum over accepted steps of the max-norm local error estimate */
	double err_max;           /* largest of those local error estimates */
	unsigned long stiff_steps;    /* accepted steps whose stiffness test fired */
	unsigned long stiff_run;      /* most stiff steps in one run (a run ends after six
				       * quiet steps in a row, as in Hairer's codes) */
	unsigned long stiff_run_now;  /* the current run */
} gb_ode_stats;

/* Consecutive stiff steps after which a run is reported stiff (Hairer's 15). */
#define GB_STIFF_RUN 15

typedef struct gb_ode gb_ode;

/*
 * A driver for sys (borrowed: it must outlive the driver) with the given method and
 * options. Returns NULL and fills err on invalid options or allocation failure.
 */
gb_ode *gb_ode_new(const gb_stepper_type *type, const gb_ode_system *sys,
		   const gb_ode_opts *opts, gb_error *err);
void gb_ode_free(gb_ode *ode);

/* Start (or restart) at (t, x): clears the step history, keeps the statistics. */
gb_status gb_ode_reset(gb_ode *ode, double t, const double *x);

/*
 * Replace the state at the current time (a renormalisation of tangent vectors, an
 * impulse): f is evaluated afresh, the step size and the statistics are kept. Returns
 * GB_OK, or GB_ENONFINITE when f is not finite at the new state.
 */
gb_status gb_ode_set_state(gb_ode *ode, const double *x);

/*
 * The right-hand side changed at the current time (a switch of a piecewise forcing):
 * f is evaluated afresh, so no value from before the switch is reused (FSAL), and
 * methods that keep a history (multistep) restart. Returns as gb_ode_reset.
 */
gb_status gb_ode_refresh(gb_ode *ode);

/*
 * Take one accepted step towards t_stop, never past it; the step ends exactly on t_stop
 * when it reaches it. Returns GB_OK, GB_ESTEP (step size underflow), or GB_ENONFINITE /
 * GB_EINVAL when the RHS failed for good.
 */
gb_status gb_ode_step(gb_ode *ode, double t_stop);

/* Current time and state (borrowed, valid until the next step). */
double gb_ode_t(const gb_ode *ode);
const double *gb_ode_x(const gb_ode *ode);
/* Start time of the last step. */
double gb_ode_t_prev(const gb_ode *ode);

/*
 * State at time t inside the last step [t_prev, t] by dense output; t is clamped.
 * Returns GB_OK, or GB_ENONFINITE when a method's extra dense stages failed (xout then
 * holds the Hermite interpolant).
 */
gb_status gb_ode_dense(gb_ode *ode, double t, double *xout);

const gb_ode_stats *gb_ode_get_stats(const gb_ode *ode);

/* ---- saving a driver between steps (checkpoints) ------------------------------------ */

#define GB_ODE_SNAP_DIM 12        /* the largest dimension a snapshot holds */

/* What a restorable method's driver carries from one step to the next. */
typedef struct gb_ode_snap {
	size_t dim;                   /* dimension */
	double t;                     /* current time */
	double h;                     /* next trial step */
	double facold;                /* the PI controller's previous error norm */
	int last_rejected;            /* the previous attempt was rejected */
	double seg_t0, seg_stop, seg_n, seg_k;  /* fixed steps: the way to a stop */
	double x[GB_ODE_SNAP_DIM];    /* state at t */
	double dxdt[GB_ODE_SNAP_DIM]; /* f there (as the last step left it: bit for bit) */
	gb_ode_stats stats;           /* counters */
	unsigned long nonstiff;       /* the stiffness test's quiet steps in a row */
} gb_ode_snap;

/*
 * The driver's state between two steps into s: 0, or -1 when its method is not
 * restorable or dim exceeds GB_ODE_SNAP_DIM. gb_ode_snap_set: restore it into a driver of
 * the same method, options and system: the steps from there are those the saved driver
 * would have taken, bit for bit. The last step's dense output is gone (gb_ode_dense
 * gives the state until the next step). GB_OK, or GB_EINVAL for a snapshot of another
 * dimension or of non-finite values, or a method that is not restorable.
 */
int gb_ode_snap_get(const gb_ode *ode, gb_ode_snap *s);
gb_status gb_ode_snap_set(gb_ode *ode, const gb_ode_snap *s);

#endif
