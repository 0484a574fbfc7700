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
 *                       measured (the companion's own error is ~1/30 of it or less), and
 *                       the predictability horizon is the first section time where it
 *                       exceeds 0.1 rad (beyond it no pointwise error holds: chaos);
 *                       costs about 1.8x the main run with dop853,
 *   GB_ESTIMATE_PREFIX  over [0, t_p], t_p = max(4 T, t_end / 4) rounded to a section
 *                       time, extrapolated to t_end: linearly, or exponentially at the
 *                       measured rate when the running maximum of the error grew more
 *                       than 4-fold over the second half of the prefix. Cheap, but a
 *                       slowly chaotic orbit can hide its growth from a short prefix.
 *
 * Error-targeted mode (target_error > 0): the core picks the method and tolerances
 * (dop853, the fastest method of this build at every error from 1e-3 to 1e-12 in
 * `gimbal bench integrators`), starting from rtol = target / 10, measures the error with
 * GB_ESTIMATE_FULL and tightens the tolerances until it is at most the target (at most
 * 4 runs, down to rtol 1e-13), or stops when the run outlives twice its
 * predictability horizon (chaos), saying so (target_met = 0).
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
} gb_simulate_spec;

/*
 * The reported global error is GB_GLOBAL_MARGIN times the measured difference to the
 * companion, for the companion's own error: a hundredth of the tolerance gives dop853
 * 18 to 400 times less error in `gimbal bench integrators`; 1.25 covers a ratio of 4.
 */
#define GB_GLOBAL_MARGIN 1.25

typedef struct gb_global_error {
	int done;            /* a gb_estimate_kind: the estimate made (0: none) */
	double value;        /* estimated max error over the section points up to t_end,
			      * GB_GLOBAL_MARGIN included */
	double prefix;       /* measured max error over the section points in [0, t_p] */
	double t_prefix;     /* t_p (t_end for FULL) */
	int exponential;     /* PREFIX: the error grew exponentially over the prefix */
	double rate;         /* its growth rate per tau unit, when exponential */
	double horizon;      /* predictability horizon: FULL, the first section time with
			      * an error above 0.1; PREFIX, where the extrapolated error
			      * reaches 0.1; INFINITY when not reached */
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
	int target_met;           /* error mode: the estimate is at most the target */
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
