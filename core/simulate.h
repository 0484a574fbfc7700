/*
 * simulate.h: the simulate analysis. Integrate the model from `initial` over
 * [0, t_end], drop [0, transient), and return
 *   - the trajectory sampled at evenly spaced times over [transient, t_end] (at most
 *     max_points of them, by dense output: never the raw steps),
 *   - the stroboscopic section: the states at tau = n T in [transient, t_end]
 *     (steps land exactly on these times; beta is not wrapped),
 *   - the drift of the invariants that apply (p when k1 = 0; E when also k2 = gamma = 0
 *     and no torque),
 *   - accuracy (method, tolerances, steps, local error estimates, and a global error
 *     estimate from a companion run) and cost,
 *   - on request (spectrum.samples > 0), the power spectrum of one component
 *     (gb_spectrum_run, spectrum.h) from spectrum.samples evenly spaced samples over
 *     [transient, t_end], taken by dense output during the same integration (only the
 *     main run's: the companion and the earlier attempts of the error-targeted mode
 *     sample nothing that is kept); the samples are freed once the spectrum is made.
 *
 * Global error estimate: a companion run at a hundredth of the tolerances (fixed steps:
 * half the step, with Richardson's factor 1/(1 - 2^-p)), compared with the main run on
 * the section points. Two extents:
 *   GB_ESTIMATE_FULL    over the whole horizon: the error at every section point is
 *                       measured, and checked (below); costs about 3x the main run with
 *                       dop853,
 *   GB_ESTIMATE_PREFIX  over [0, t_p], t_p = max(4 T, t_end / 4) rounded to a section
 *                       time, extrapolated to t_end: linearly, or exponentially at the
 *                       measured rate when the running maximum of the error grew more
 *                       than 4-fold over the second half of the prefix (then checked).
 *                       Cheap, but a slowly chaotic orbit can hide its growth from a
 *                       short prefix.
 *
 * The check run. On a regular orbit the companion's own error is ~1/30 of the main run's
 * or less; on a chaotic one it is not (gamma 2.6 from (1, 3, 0), dop853 at rtol 1e-9 and
 * 1e-11 over 20 T: 3.5e-7 and 3.5e-8, a tenth, and at rtol <= 1e-13 the roundoff amplified
 * by exp(lambda t) is a floor of some 1e-9 for every method). So the companion is itself
 * compared with a run of an independent method, the check run (rk8pd for dop853, dop853
 * for the others, at the companion's rtol but not below GB_CHECK_RTOL_MIN; fixed-step
 * mains: dop853 at GB_CHECK_RTOL_MIN), on the same points, and the error at a point is
 *   e_n = |main - companion|_n + |companion - check|_n     (triangle inequality),
 * the second term bounding the companion's error by its disagreement with an
 * independent run of at least its accuracy. Made in FULL, in PREFIX when the growth was
 * exponential, and in error mode for the run that would meet the target; not when the
 * measured error already exceeds GB_HORIZON_ERROR (nothing left to check).
 *
 * The predictability horizon is the first compared section time whose error exceeds
 * GB_HORIZON_ERROR = 0.1 rad (GB_HORIZON_AT: it was crossed in the period before), the
 * run's end when only the end state was compared (GB_HORIZON_BEFORE: crossed at or before
 * it), or in PREFIX, where the exponentially extrapolated error reaches 0.1 rad
 * (GB_HORIZON_EXTRAPOLATED). A measured error above 0.1 rad always sets it: a chaotic run
 * whose error has saturated at the size of the attractor is beyond its horizon however
 * slowly the error grew over the prefix.
 *
 * Error-targeted mode (target_error > 0): the core picks the method and tolerances
 * (gb_simulate_pick: taylor for targets at most GB_SIMULATE_TAYLOR_MAX_ERROR, dop853
 * above, the fastest at equal error on the curves of `gimbal bench integrators`),
 * starting from rtol = target / GB_SIMULATE_START_RATIO (not below 1e-13), measures the error with
 * GB_ESTIMATE_FULL and tightens the tolerances until the checked estimate is at most the
 * target (at most 4 runs, down to rtol 1e-13), or stops when the run outlives twice its
 * predictability horizon (chaos), saying so (target_met = 0, unmet says why).
 *
 * Ownership: gb_simulate_run fills a caller-owned result; free its arrays with
 * gb_simulate_result_clear (safe on a zeroed or already cleared result).
 */
#ifndef GB_SIMULATE_H
#define GB_SIMULATE_H

#include <stddef.h>

#include "core/model.h"
#include "core/ode.h"
#include "core/spectrum.h"
#include "core/status.h"
#include "core/torque.h"

typedef enum gb_estimate_kind {
	GB_ESTIMATE_NONE = 0,     /* local error estimates only */
	GB_ESTIMATE_PREFIX,       /* companion over a prefix, extrapolated */
	GB_ESTIMATE_FULL          /* companion over the whole horizon */
} gb_estimate_kind;

/*
 * The spectrum of a simulate run. Samples at tau_i = transient + i dt, i = 0 .. n - 1,
 * dt = (t_end - transient) / (n - 1). Harmonic bands of half width
 * GB_SPECTRUM_HARMONIC_BINS bins around m eta / (2 pi); flatness over
 * 0 < f <= GB_SPECTRUM_FLAT_HARMONICS eta / (2 pi).
 */
typedef struct gb_simulate_spectrum {
	size_t samples;     /* n; 0: no spectrum */
	int component;      /* 0, 1, 2: x1 = alpha_dot, x2 = beta, x3 = beta_dot */
	size_t segments;    /* Welch segments */
	double overlap;     /* requested overlap, [0, 0.95] */
	size_t max_bins;    /* most PSD values returned */
} gb_simulate_spectrum;

#define GB_SPECTRUM_HARMONIC_BINS 3.0     /* w: covers the Hann main lobe (+-2 bins) */
#define GB_SPECTRUM_FLAT_HARMONICS 16.0   /* flatness band: up to 16 eta / (2 pi) */
#define GB_SPECTRUM_MIN_PERIODS 12.0      /* least forcing periods per segment (4 w) */
#define GB_SPECTRUM_MIN_PER_PERIOD 8.0    /* least samples per forcing period */
#define GB_SPECTRUM_PER_PERIOD 256.0      /* default samples per forcing period */
#define GB_SPECTRUM_MIN_SAMPLES 256
#define GB_SPECTRUM_DEFAULT_SAMPLES_MIN 4096
#define GB_SPECTRUM_SEGMENTS_DEFAULT 8
#define GB_SPECTRUM_SEGMENTS_MAX 4096
#define GB_SPECTRUM_OVERLAP_DEFAULT 0.5
#define GB_SPECTRUM_MAX_BINS_DEFAULT 2048
#define GB_SPECTRUM_MAX_BINS_LIMIT 65536

struct gb_sim_snap;

typedef struct gb_simulate_spec {
	gb_model model;                 /* parameters (checked by gb_simulate_run) */
	double initial[3];              /* (alpha_dot, beta, beta_dot) at tau = 0 */
	double t_end;                   /* end of the run, tau units, > 0 */
	double transient;               /* dropped before output, 0 <= transient < t_end */
	const gb_stepper_type *method;  /* integration method */
	gb_ode_opts ode;                /* tolerances (adaptive) or step h (fixed) */
	size_t max_points;              /* most trajectory samples returned, >= 2 */
	gb_torque torque;               /* open-loop control torque (zeroed: none) */
	double target_error;            /* > 0: error-targeted mode (method and ode ignored) */
	int estimate;                   /* a gb_estimate_kind (error-targeted mode: FULL) */
	gb_simulate_spectrum spectrum;  /* the spectrum asked for (zeroed: none) */
	/* Optional (NULL: none), for the caller's progress report: told the stage of the
	 * call, a static string ("transient" and "recording" in a main run, before and
	 * after spec.transient; "error estimate" in a companion or check run; "spectrum",
	 * after the last run), and the forcing periods reached in the integration in
	 * progress (tau / T; -1 in "spectrum"). Called just before each progress call of
	 * a run (so never more often; a run without a progress function reports none) and
	 * once as the spectrum starts, from the calling thread. It changes nothing in the
	 * result. */
	void (*stage)(const char *stage, double period, void *ctx);
	void *stage_ctx;                /* its context */
	/* Checkpoints (NULL: none; see gb_sim_snap below): save(snap, save_ctx) is called
	 * at every section time a restorable method lands on (borrowed for the call; save
	 * decides itself, by its clock, whether to keep it); resume: a state save was given
	 * by an earlier run of this spec, from which the run goes on to the same result, bit
	 * for bit (the wall times aside). */
	void (*save)(const struct gb_sim_snap *snap, void *save_ctx);
	void *save_ctx;
	const struct gb_sim_snap *resume;
} gb_simulate_spec;

/*
 * The reported global error is GB_GLOBAL_MARGIN times the measured difference to the
 * companion, for the companion's own error: a hundredth of the tolerance gives dop853
 * 18 to 400 times less error in `gimbal bench integrators`; 1.25 covers a ratio of 4.
 */
#define GB_GLOBAL_MARGIN 1.25
/* The error at which a run has lost its pointwise meaning: the predictability horizon. */
#define GB_HORIZON_ERROR 0.1
/* The tightest rtol of the check run (rk8pd's roundoff grows below it). */
#define GB_CHECK_RTOL_MIN 1e-13

typedef enum gb_horizon_kind {
	GB_HORIZON_NONE = 0,      /* not reached (horizon = INFINITY) */
	GB_HORIZON_AT,            /* the first section time with an error above 0.1 */
	GB_HORIZON_BEFORE,        /* the error was above 0.1 here, first crossed at or before */
	GB_HORIZON_EXTRAPOLATED   /* PREFIX: where the extrapolated error reaches 0.1 */
} gb_horizon_kind;

/* Why the error-targeted mode stopped short of its target. */
typedef enum gb_unmet_kind {
	GB_UNMET_NONE = 0,        /* met, or not in error mode */
	GB_UNMET_HORIZON,         /* chaos: the run outlives twice its predictability horizon */
	GB_UNMET_TOLERANCE,       /* rtol is at its floor 1e-13 */
	GB_UNMET_ATTEMPTS         /* 4 runs made */
} gb_unmet_kind;

typedef struct gb_global_error {
	int done;            /* a gb_estimate_kind: the estimate made (0: none) */
	double value;        /* estimated max error over the section points up to t_end,
			      * GB_GLOBAL_MARGIN included (and the check, when made) */
	double prefix;       /* measured max error over the section points in [0, t_p]:
			      * max_n e_n (see the check run) */
	double companion;    /* max_n |main - companion|_n alone (Richardson's factor in) */
	int checked;         /* the check run was made */
	const gb_stepper_type *check_method;  /* its method (NULL: none) */
	double check_rtol;   /* its rtol */
	double check;        /* max_n |companion - check|_n */
	double t_prefix;     /* t_p (t_end for FULL) */
	int exponential;     /* PREFIX: the error grew exponentially over the prefix */
	double rate;         /* its growth rate per tau unit, when exponential */
	double horizon;      /* predictability horizon (see above); INFINITY when not
			      * reached */
	int horizon_kind;    /* a gb_horizon_kind: how horizon was found */
	unsigned long nfe;   /* RHS evaluations of the companion run */
	double wall_s;       /* its wall time */
} gb_global_error;

typedef struct gb_invariant_drift {
	int applies;        /* 1 when the invariant is conserved by this model */
	double initial;     /* its value at tau = 0 */
	double max_abs;     /* max over accepted steps of |I(tau) - I(0)| */
	double max_rel;     /* max_abs / |I(0)| (or max_abs when I(0) = 0) */
} gb_invariant_drift;

typedef struct gb_simulate_result {
	size_t n;                 /* trajectory samples */
	double *t;                /* n times */
	double *x;                /* 3 n states, row-major */
	size_t n_section;         /* section points */
	double *section_t;        /* n_section times n T */
	double *section_x;        /* 3 n_section states */
	gb_invariant_drift p;     /* momentum of the cyclic angle */
	gb_invariant_drift E;     /* energy */
	gb_ode_stats stats;       /* steps, RHS evaluations, local error estimates */
	double h_used;            /* fixed-step methods: the largest step used (landing on stops) */
	unsigned long switches;   /* torque discontinuities stepped onto */
	const gb_stepper_type *method;  /* the method used (the picked one in error mode) */
	gb_ode_opts ode;          /* the tolerances or step used */
	int attempts;             /* error mode: main runs made (1 otherwise) */
	int target_met;           /* error mode: the checked estimate is at most the target */
	int unmet;                /* error mode: a gb_unmet_kind, why not met */
	gb_global_error global;   /* the global error estimate (global.done = 0: none) */
	unsigned long nfe_total;  /* RHS evaluations of the whole call: every attempt and
				   * companion run */
	double wall_total;        /* wall time of the whole call, seconds */
	double wall_s;            /* wall time of the integration, seconds */
	int has_spectrum;         /* 1 when spectrum holds the spectrum asked for */
	gb_spectrum spectrum;     /* of spec.spectrum.component */
	double *spectrum_x;       /* during the run: the samples (freed once used) */
	size_t spectrum_n;        /* samples taken */
} gb_simulate_result;

/*
 * Checkpoints. A call of gb_simulate_run is a sequence of integrations (the main run,
 * its companion and check runs, again for each attempt of the error-targeted mode), each
 * a pure function of its spec. A snapshot holds the output of every integration that
 * finished (what the call goes on to use: the trajectory, sections, spectrum samples,
 * counters, and the section states it compares) and the state of the one under way at a
 * section time: its output so far, its loop (next section, torque piece, the forcing's
 * base) and its driver (core/ode.h's gb_ode_snap). A resumed call takes the finished
 * integrations' outputs instead of running them and goes on with the one under way.
 * Only a restorable method's integration is saved under way (rk4, dopri5, dop853,
 * taylor; GSL's methods are not: the snapshot of a call then waits for the next
 * integration of a restorable one, and holds the finished outputs).
 */
#define GB_SIM_RUNS_MAX 12        /* integrations of one call: 4 attempts x 3 */

/* One integration: its identity, its output, and (under way) its state. */
typedef struct gb_sim_run {
	char method[16];                /* its method's name (checked on resume) */
	gb_ode_opts ode;                /* its tolerances or step (checked) */
	double t_end, transient;        /* its times (checked) */
	size_t cap_points;              /* its arrays' sizes: trajectory samples, */
	size_t cap_section;             /* section points, */
	size_t cap_spectrum;            /* spectrum samples, */
	long cap_probe;                 /* probed section states (the estimate's) */
	int finished;                   /* 1: done (res is what it returned) */
	gb_simulate_result res;         /* its output: res.n, n_section, spectrum_n say how
					 * much of t, x, section_t, section_x, spectrum_x is
					 * filled (the arrays hold as many); the scalars as the
					 * run left them (under way: p, E, switches) */
	double *probe;                  /* the probed states, 3 per section ... */
	long nprobe;                    /* ... how many are filled */
	/* under way: */
	long n;                         /* the next section index to stop at */
	unsigned long steps;            /* accepted steps so far */
	long piece;                     /* the torque piece */
	gb_forcing forcing;             /* sin(eta tau)'s base */
	gb_ode_snap drv;                /* the driver */
} gb_sim_run;

/* What save is given and resume takes: runs[0 .. nruns - 2] finished, runs[nruns - 1]
 * under way (or finished too). Pointers borrowed (save) or the caller's (resume). */
typedef struct gb_sim_snap {
	int nruns;                      /* 1 .. GB_SIM_RUNS_MAX */
	const gb_sim_run *runs;
} gb_sim_snap;

/*
 * The error-targeted mode's method for a requested error: taylor at errors up to
 * GB_SIMULATE_TAYLOR_MAX_ERROR, dop853 above (simulate.c cites the measurements).
 */
#define GB_SIMULATE_TAYLOR_MAX_ERROR 1e-3

/*
 * The start tolerance of the error-targeted mode: rtol = target / GB_SIMULATE_START_RATIO
 * (atol = rtol / 100), so that the first run already meets the request on the bench's
 * cases (simulate.c cites the measurements) and the tightening runs are the exception.
 */
#define GB_SIMULATE_START_RATIO 100
const gb_stepper_type *gb_simulate_pick(double target_error);

/* Default and limits used by parsers. */
#define GB_SIMULATE_MAX_POINTS_DEFAULT 2000
#define GB_SIMULATE_MAX_POINTS_LIMIT 1000000

/*
 * Run. Returns GB_OK; GB_EINVAL with err->field for a bad spec (model physics, times,
 * options); GB_ECANCELED when progress asked to stop; GB_ESTEP or GB_ENONFINITE when the
 * integration failed; GB_ENOMEM. On failure the result holds nothing to free.
 */
gb_status gb_simulate_run(const gb_simulate_spec *spec, gb_progress_fn progress, void *ctx,
			  gb_simulate_result *res, gb_error *err);

void gb_simulate_result_clear(gb_simulate_result *res);

/*
 * Check the spectrum request of spec against its times and period (spec->t_end,
 * transient and model already valid): component in 0..2, samples in
 * [GB_SPECTRUM_MIN_SAMPLES, GB_SPECTRUM_MAX_SAMPLES] and at least
 * GB_SPECTRUM_MIN_PER_PERIOD per forcing period, segments in
 * [1, GB_SPECTRUM_SEGMENTS_MAX] with at least GB_SPECTRUM_MIN_SEGMENT samples each
 * (gb_spectrum_plan) and each at least GB_SPECTRUM_MIN_PERIODS forcing periods long
 * (else the harmonic bands cover most of the axis), overlap in [0, 0.95], max_bins in
 * [16, GB_SPECTRUM_MAX_BINS_LIMIT]. GB_OK (also when no spectrum is asked for), or
 * GB_EINVAL with err->field "output/spectrum/<field>".
 */
gb_status gb_simulate_spectrum_check(const gb_simulate_spec *spec, gb_error *err);

/*
 * The default sample count for spec's times: the power of two giving at least
 * GB_SPECTRUM_PER_PERIOD samples per forcing period over [transient, t_end], within
 * [GB_SPECTRUM_DEFAULT_SAMPLES_MIN, GB_SPECTRUM_MAX_SAMPLES].
 */
size_t gb_simulate_spectrum_default_samples(const gb_simulate_spec *spec);

#endif
