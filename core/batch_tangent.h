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
 * The same, and the state of every lane at every tau = k T, k = 0 .. n (n = transient +
 * align + periods, equal in every lane), into sections[(l (n + 1) + k) 3 + i] (sections
 * NULL: none): the landing points of the run (the transient's period ends, the QR times
 * that are whole periods), as gb_section_run would give them with dop853 on this run's
 * steps. The control kind's batched scan rows take their section points from here.
 */
gb_status gb_batch_lyapunov_run_sec(const gb_lyapunov_spec *specs, size_t L,
				    gb_batch_isa isa, gb_progress_fn progress, void *ctx,
				    gb_lyapunov_result *res, double *sections, gb_error *err);

#endif
