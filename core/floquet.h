/*
 * floquet.h: Floquet multipliers of a periodic orbit of the forced flow: the eigenvalues
 * of the monodromy matrix Phi(t0 + duration, t0) integrated along the orbit from x0 at
 * t0 (duration = q T for a period-q orbit on the section). Also the closing defect of the
 * orbit: x(t0 + duration) - x0 with beta modulo 2 pi.
 */
#ifndef GB_FLOQUET_H
#define GB_FLOQUET_H

#include "core/model.h"
#include "core/ode.h"
#include "core/status.h"
#include "core/torque.h"

typedef struct gb_floquet_result {
	double mult[3][2];     /* multipliers [re, im], by modulus, largest first */
	double monodromy[9];   /* Phi, row-major */
	double defect;         /* max-norm of x(t0 + duration) - x0, beta modulo 2 pi */
	double x_end[3];       /* x(t0 + duration) */
	gb_ode_stats stats;    /* cost */
} gb_floquet_result;

/*
 * Integrate the state and its fundamental matrix from (t0, x0) over duration with the
 * given method (torque may be NULL). Returns GB_OK, GB_EINVAL, GB_ESTEP, GB_ENONFINITE,
 * GB_ENOMEM, GB_ENOCONV (the eigenvalue solver failed).
 */
gb_status gb_floquet_run(const gb_model *m, const gb_torque *torque, const double x0[3],
			 double t0, double duration, const gb_stepper_type *method,
			 const gb_ode_opts *opts, gb_floquet_result *res, gb_error *err);

#endif
