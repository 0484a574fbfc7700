/*
 * lyapunov.h: the Lyapunov spectrum of the 3-dimensional flow (on the stroboscopic
 * time line, so the forced system's time direction is not counted) by the QR method of
 * Benettin et al. on the variational equations: the fundamental matrix is integrated with
 * the state on the same steps and re-orthonormalised by modified Gram-Schmidt every
 * `renormalize` tau units (steps land there), the logarithms of the diagonal of R summed.
 *
 * Alignment: the QR frame starts as the identity and needs a while to turn onto the
 * Lyapunov directions; the logarithms of that start-up, a few units whatever the length,
 * would bias every mean by O(1) / (averaging time) and, all of it in the first block,
 * dominate the spread of the block means (gamma 2.9, a period-1 orbit: a standard error
 * of 9.6e-5 from 500 periods, all of it start-up, against 1e-9 without). So the frame is
 * first carried `align_periods` periods with the QR steps but without summing them.
 *
 * Error: the averaging time is split into `blocks` equal blocks; each exponent's error is
 * the standard error of its block means (sd / sqrt(blocks)): the statistical error of
 * the finite-time fluctuation. Apart from it, bias estimates the start-up bias left in
 * the mean: half the difference between the means over the first and the second half of
 * the averaging, which for a start-up contribution C (in log units) is
 * (2 C / tot - 0) / 2 = C / tot, the bias of the whole mean; on a fluctuating (chaotic)
 * orbit it is noise of about the standard error. |bias| well above 2 errors says a
 * start-up is left (a longer align_periods or periods removes it).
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
	long align_periods;             /* then periods with the QR steps, not averaged */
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
	double bias[3];         /* start-up bias estimate: (first half - second half) / 2 */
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
