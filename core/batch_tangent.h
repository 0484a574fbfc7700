/*
 * batch_tangent.h: Lyapunov spectra of many trajectories in lockstep (the per-value work
 * of a Lyapunov sweep, L values at once), the batched counterpart of gb_lyapunov_run.
 *
 * Lanes of W = 4 (baseline, AVX2) or 8 (AVX-512) trajectories share every vector
 * operation of dop853's stages on the 13 variables of the scalar run, y = (x, Phi, D):
 * the state, the tangent frame (Phi' = J Phi, the analytic Jacobian once per stage and
 * lane, its middle row (0, 0, 1) used as in lyapunov.c) and the divergence integral.
 * The sine and cosine of beta come from the batched stepper's vector sincos (batch.h,
 * within an ulp of libm); sin(eta tau) of the stages by angle addition from one vector
 * sincos a step, lane by lane. Steps are per lane: each lane has its own time, step
 * size and error control, the controller of gb_ode with dop853's error norm over the 13
 * variables (run on whole vectors under per-lane masks, its two powers by batch.h's
 * vector e^(y log x) in place of libm's pow: step sizes may differ from the scalar
 * run's in the last bits), the same initial step, landing exactly on every QR time, the frame
 * re-orthonormalised by the same Gram-Schmidt at the same times (lyapunov_impl.h), f
 * evaluated afresh after each, the logarithms summed into the same blocks. So a lane
 * takes the scalar run's steps up to rounding: on a periodic orbit its exponents agree
 * with gb_lyapunov_run's to the integration error; on chaos the trajectories part after
 * some periods and the exponents agree within the stated (statistical) errors.
 * Every lane's numbers depend on its own data alone, never on the other lanes of its
 * group, so results do not depend on the grouping, the path or the number of workers.
 *
 * The transient (state only) is the same kernel on the 3 state variables, with
 * gb_section_run's loop (landing on every tau = k T, its own initial step), progress
 * and cancel as in the tangent part (checked after every vector step, reported every
 * 5 ms).
 *
 * Torques: each lane its own (of one kind in the batch: a torque sweep's values), with
 * gb_lyapunov_run's stops on its switch times (in the transient and the tangent run) and
 * f afresh after each; a periodic torque by a vector sincos at every stage.
 *
 * Dither inside the nonlinearity (the control kind's, gb_batch_dither below): the
 * gravity term J11 g sin(beta) becomes J11 g sin(beta + d(tau)) = J11 g (s cos d +
 * c sin d) with s, c the sine and cosine of beta, d constant on each piece of its
 * square wave, so cos d and sin d are per-lane constants of the piece; its beta
 * derivative, in the Jacobian's d/dbeta terms, J11 g (c cos d - s sin d). The wave's
 * switches are the lane's stops as a square torque's are (the lane's torque is the
 * wave, its levels sin(+-A) taken as sin d, no torque beside it).
 *
 * Limits: the method is dop853 with rtol and atol only (ode.h = 0, hmax = 0, max_steps
 * = 0), and the L specs equal in everything but model, torque and initial state.
 * Thread-safety: pure apart from the caller's buffers.
 */
#ifndef GB_BATCH_TANGENT_H
#define GB_BATCH_TANGENT_H

#include <stddef.h>

#include "core/batch.h"
#include "core/lyapunov.h"

/* 1 when gb_batch_lyapunov_run accepts this spec (dop853, rtol/atol only). */
int gb_batch_lyapunov_supported(const gb_lyapunov_spec *s);

/*
 * Run specs[0 .. L-1] into res[0 .. L-1] (as gb_lyapunov_run would, see above) with the
 * path isa (AUTO: the widest the CPU has). progress (may be NULL) gets the fraction of
 * the whole batch done, at most every 5 ms; a nonzero return cancels. res[l].wall_s is
 * the batch's wall time shared out over its lanes; res[l].stats the lane's own steps
 * and RHS evaluations (a vector evaluation counts once in each lane it serves). Returns GB_OK; GB_EINVAL with err->field (a spec
 * the batch does not support, specs that differ in more than model and start, a path
 * the CPU lacks); GB_ECANCELED; GB_ESTEP, GB_ENONFINITE (err says which lane);
 * GB_ENOMEM.
 */
gb_status gb_batch_lyapunov_run(const gb_lyapunov_spec *specs, size_t L, gb_batch_isa isa,
				gb_progress_fn progress, void *ctx, gb_lyapunov_result *res,
				gb_error *err);

/*
 * A lane's dither inside the gravity term over its tangent run (tau >= t0, the
 * transient's end: the control's switch-on; none in the transient): d(tau) = +-A, +
 * first, `frequency` cycles per tau unit from t0, or averaged the term J11 g cos(A)
 * sin(beta) (MODEL.md's sin(beta) -> sin(beta + d); control.h's DITHER, where
 * NONLINEARITY).
 */
typedef struct gb_batch_dither {
	double amplitude;   /* A, rad */
	double frequency;   /* cycles per tau unit (> 0 and finite unless averaged) */
	int averaged;       /* 1: cos(A) sin(beta), no wave and no stops */
} gb_batch_dither;

/*
 * The same, and the state of every lane at every tau = k T, k = 0 .. n (n = transient +
 * align + periods, equal in every lane), into sections[(l (n + 1) + k) 3 + i] (sections
 * NULL: none): the landing points of the run (the transient's period ends, the QR times
 * that are whole periods), as gb_section_run would give them with dop853 on this run's
 * steps. The control kind's batched scan rows take their section points from here.
 * dither NULL: none; else dither[l] is lane l's (every lane dithered, the specs'
 * torques GB_TORQUE_NONE: else GB_EINVAL "torque").
 */
gb_status gb_batch_lyapunov_run_sec(const gb_lyapunov_spec *specs, size_t L,
				    gb_batch_isa isa, gb_progress_fn progress, void *ctx,
				    gb_lyapunov_result *res, double *sections,
				    const gb_batch_dither *dither, gb_error *err);

/*
 * The batched run's fused field at one point, for checks (the baseline path's, every
 * lane the same): y = (x, Phi by rows, D) -> dy at tau, with s's model and torque (or,
 * d not NULL, d's dither, its wave from s->transient_periods T on) on the piece that
 * contains tau. With Phi = I, dy[3 .. 11] is the Jacobian of x' by rows and dy[12]
 * its trace. Pure.
 */
void gb_batch_lyapunov_field(const gb_lyapunov_spec *s, const gb_batch_dither *d, double tau,
			     const double y[13], double dy[13]);

#endif
