/*
 * lyapunov.h: the Lyapunov spectrum of the 3-dimensional flow (on the stroboscopic
 * time line, so the forced system's time direction is not counted) by the QR method of
 * Benettin et al. on the variational equations: the fundamental matrix is integrated with
 * the state on the same steps and re-orthonormalised by modified Gram-Schmidt every
 * `renormalize` tau units (steps land there), the logarithms of the diagonal of R summed.
 *
 * Error: the averaging time is split into `blocks` equal blocks; each exponent's error is
 * the standard error of its block means (sd / sqrt(blocks)), which covers the finite-
 * time fluctuation and, for periodic orbits, the slow convergence of the sum.
 *
 * Sum rule: the sum of the exponents equals the time mean of the divergence trace J of the
 * flow; the divergence is integrated as an extra component, independent of the QR step,
 * and both are reported.
 */
#ifndef GB_LYAPUNOV_H
#define GB_LYAPUNOV_H

#include "core/model.h"
#include "core/ode.h"
#include "core/status.h"
#include "core/torque.h"

typedef struct gb_lyapunov_spec {
	gb_model model;                 /* parameters (checked) */
	double initial[3];              /* state at tau = 0 */
	long transient_periods;         /* periods integrated before averaging (state only) */
	long periods;                   /* averaging length, in forcing periods, >= 1 */
	double renormalize;             /* QR interval in tau (0: T / 32); T must be a
					 * multiple: rounded to T / round(T / renormalize) */
	int blocks;                     /* blocks of the error estimate (0: 10) */
	const gb_stepper_type *method;  /* integration method */
	gb_ode_opts ode;                /* its tolerances or step */
	gb_torque torque;               /* open-loop torque (zeroed: none) */
} gb_lyapunov_spec;

typedef struct gb_lyapunov_result {
	double exponents[3];    /* largest first, per tau unit */
	double error[3];        /* standard errors from the blocks */
	double divergence;      /* time mean of trace J over the averaging */
	double sum;             /* exponents[0] + exponents[1] + exponents[2] */
	double winding;         /* mean turns of beta per forcing period over the averaging */
	double renormalize;     /* the QR interval used */
	int blocks;             /* the blocks used */
	double end[3];          /* state at the end (to start the next value of a sweep) */
	gb_ode_stats stats;     /* cost (transient and averaging) */
	double wall_s;          /* wall time */
} gb_lyapunov_result;

/*
 * Run. Returns GB_OK; GB_EINVAL with err->field; GB_ECANCELED; GB_ESTEP, GB_ENONFINITE;
 * GB_ENOMEM. The result holds no allocation.
 */
gb_status gb_lyapunov_run(const gb_lyapunov_spec *s, gb_progress_fn progress, void *ctx,
			  gb_lyapunov_result *res, gb_error *err);

#endif
