/*
 * batch.h: many trajectories of the model in lockstep, the section of each (the
 * per-value work of a bifurcation diagram, L values at once).
 *
 * L lanes, each with its own parameters (gb_model) and start, are advanced with the
 * tableau of dop853 (core/dop853.c) in structure-of-arrays form: a group of W lanes
 * (W = 4 doubles with AVX2 or the baseline, 8 with AVX-512) shares every stage's
 * arithmetic and the right-hand side, with a vector sin/cos of beta at every stage
 * (gb_batch_sincos) and of eta tau once a step (the stages' sin(eta tau) by angle
 * addition, as gb_forcing does, in each lane whose |eta h| <= 1/8, by a direct sincos
 * in the others). Steps are per lane: each lane has its own time, step size and error
 * control, the controller of gb_ode (Hairer's PI control of DOP853, the same
 * initial step, landing exactly on every tau = n T with the 1.01 rule), run on whole
 * vectors under per-lane masks, with its two powers by a vector e^(y log x)
 * (gb_batch_pow) in place of libm's pow; so a lane takes the steps gb_section_run with
 * dop853 would take up to rounding (the RHS's sines differ by an ulp or so and the step
 * factors by a few, so a near-threshold accept decision can differ and the lanes then
 * agree to the tolerance's global error, not bitwise). A lane that has all its section
 * points hands its slot of the vector to the next lane of the call not yet started
 * (lanes run in order, W at a time); slots idle (h = 0) only at the call's end.
 *
 * The path is chosen at run time (__builtin_cpu_supports): AVX-512F, AVX2, or the
 * baseline (the same code compiled for plain x86-64, SSE2). No path contracts a*b+c
 * into an FMA (ISO C, -ffp-contract=off) and no lane's arithmetic depends on another
 * lane's (nothing is decided for a whole vector), so every path gives bitwise the same
 * results, and a lane the same numbers whatever lanes share its vector or its call
 * (tests/core/test_batch.c checks both).
 *
 * Torques (opts->torques, one per lane, of one kind; NULL: none): a lane stops on its
 * torque's switch times as gb_section_run does (t_on, the square wave's half periods:
 * each a landing point of the step control like tau = n T) and evaluates f afresh there
 * (gb_ode_refresh: one more RHS evaluation); the torque of the lane's current piece
 * enters the RHS as in gb_model_rhs_g (a periodic one by a vector sincos of omega tau +
 * phase at every stage, within an ulp of libm's sin). Without one (m = 0) a lane's
 * numbers are those of the build before torques, bit for bit.
 *
 * Thread-safety: pure apart from the caller's buffers; no global state (but for the CPU
 * detection of __builtin_cpu_init, idempotent).
 */
#ifndef GB_BATCH_H
#define GB_BATCH_H

#include <stddef.h>

#include "core/model.h"
#include "core/status.h"
#include "core/torque.h"

typedef enum gb_batch_isa {
	GB_BATCH_AUTO = 0,     /* the widest the CPU supports */
	GB_BATCH_BASELINE,     /* x86-64 baseline (SSE2), 4 lanes a group */
	GB_BATCH_AVX2,         /* AVX2, 4 lanes a group */
	GB_BATCH_AVX512        /* AVX-512F, 8 lanes a group */
} gb_batch_isa;

/*
 * The cost of one lane, counted as gb_ode counts a scalar dop853 run (gb_ode_stats):
 * one RHS evaluation at the start, one for the initial step, twelve per trial step
 * (stages 2..12 and the FSAL stage at the new point); a lane idling at h = 0 while its
 * group finishes is not counted. err_sum: the sum over accepted steps of the max-norm
 * local error estimate h |e5| (gb_ode_stats.err_sum).
 */
typedef struct gb_batch_lane {
	unsigned long nfe;       /* RHS evaluations of this lane */
	unsigned long accepted;  /* accepted steps */
	unsigned long rejected;  /* rejected steps */
	double err_sum;          /* sum of the local error estimates of accepted steps */
} gb_batch_lane;

/* Zero-initialised fields beyond rtol and atol mean: auto path, no callback, no lanes. */
typedef struct gb_batch_opts {
	double rtol;           /* relative tolerance, > 0 */
	double atol;           /* absolute tolerance, > 0 */
	gb_batch_isa isa;      /* path (AUTO: detect) */
	/*
	 * Progress and cancel (status.h): called with the fraction of the lanes' periods
	 * done, at most every 5 ms (the clock is read every 64 vector steps, a few hundred
	 * microseconds); a nonzero return stops the run with GB_ECANCELED. NULL: none.
	 */
	gb_progress_fn progress;
	void *progress_ctx;     /* its context */
	gb_batch_lane *lanes;   /* NULL, or L counters the run fills (lane order) */
	const gb_torque *torques; /* NULL (no torque), or L torques of one kind (lane order) */
	double t0;              /* start time of every lane (0: tau = 0); the section points
				 * are at t0 + k T_l (a section phase); finite, |t0| <= 1e6 */
} gb_batch_opts;

typedef struct gb_batch_stats {
	unsigned long accepted;  /* accepted steps, summed over the lanes */
	unsigned long rejected;  /* rejected steps, summed over the lanes */
	unsigned long group_steps; /* vector steps taken (one per group iteration) */
	gb_batch_isa isa;        /* the path used */
	unsigned long nfe;       /* RHS evaluations summed over the lanes (gb_batch_lane) */
	double err_sum;          /* local error estimates summed over the lanes */
	int width;               /* lanes a vector group: 4 or 8 */
} gb_batch_stats;

/* 1 when the CPU can run that path (AUTO and BASELINE always). */
int gb_batch_isa_supported(gb_batch_isa isa);
/* "baseline", "avx2", "avx512", "auto". */
const char *gb_batch_isa_str(gb_batch_isa isa);

/*
 * Section points of L trajectories: lane l starts at initial[l] at tau = t0 (opts->t0,
 * 0 by default) with models[l] (each checked), drops transient_periods (>= 0) periods
 * T_l = 2 pi / eta_l and keeps sample_periods (>= 1) points at tau = t0 + (transient + k)
 * T_l into
 * out[(l * sample_periods + k) * 3 + i] (beta not wrapped), as gb_section_run does.
 * stats may be NULL. Allocates a few kB of workspace per call. Returns GB_OK, GB_EINVAL
 * with err->field (a bad model, state, count or tolerance; a path the CPU lacks),
 * GB_ENOMEM, GB_ECANCELED (opts->progress asked to stop; out is then partly written),
 * GB_ESTEP (step size underflow in some lane) or GB_ENONFINITE.
 */
gb_status gb_batch_section_run(const gb_model *models, const double (*initial)[3], size_t L,
			       long transient_periods, long sample_periods,
			       const gb_batch_opts *opts, double *out, gb_batch_stats *stats,
			       gb_error *err);

/*
 * sin and cos of n values (any finite double; |x| > 1e5 goes to libm lane by lane) with
 * the path isa (AUTO: detect); the vector routine the stepper uses, for tests. Within
 * about 1 ulp of libm (tests/core/test_batch.c measures it).
 */
gb_status gb_batch_sincos(const double *x, size_t n, gb_batch_isa isa, double *s, double *c);

/*
 * x[i]^y for n values x in [1e-300, 1e300] with |y log x| <= 700, with the path isa
 * (AUTO: detect): e^(y log x) by the vector log and exp of the stepper's controller
 * (fdlibm's algorithms), for tests. Its error against libm's pow grows with |y log x|:
 * tests/core/test_batch.c measures it over the controller's range.
 */
gb_status gb_batch_pow(const double *x, size_t n, double y, gb_batch_isa isa, double *out);

#endif
