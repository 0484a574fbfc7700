/*
 * spectrum.h: the one-sided power spectral density of an evenly sampled signal by
 * Welch's method, and two numbers that say how broadband it is.
 *
 * Welch: the n samples x_i (spacing dt) lose their mean; K segments of L samples each,
 * hop S, are multiplied by the periodic Hann window w_j = (1 - cos(2 pi j / L)) / 2 and
 * transformed by GSL's mixed-radix real FFT. L is the largest 5-smooth number
 * (2^a 3^b 5^c, so the FFT stays O(L log L)) with (K - 1) S + L <= n for the requested
 * overlap o, L <= n / (1 + (K - 1)(1 - o)); then S = min(L, floor((n - L) / (K - 1))),
 * so the segments reach to within K - 1 samples of the end and the overlap used,
 * 1 - S / L, is at most the requested one. Bins f_k = k df, df = 1 / (L dt),
 * k = 0 .. floor(L / 2); the Nyquist frequency is 1 / (2 dt).
 *
 *   P_raw(f_k) = c_k dt / (K U) sum_segments |X_k|^2,  U = sum_j w_j^2,
 *   c_k = 2, except 1 at k = 0 and (L even) at k = L / 2,
 *
 * is the textbook density scaling: sum_k P_raw df is the window-weighted power of the
 * segments, equal to the variance only on average. The returned PSD is P_raw times
 * scale = var / (sum_k P_raw df), var = (1/n) sum (x_i - mean)^2, so that Parseval holds
 * exactly, sum_k P(f_k) df = var (to round-off). For a stationary signal scale -> 1; it
 * is returned so a caller can see the correction. A sinusoid A sin(2 pi f0 t) with f0 on
 * a bin puts A^2 / 2 into three bins: P(f0) = A^2 / (2 ENBW df), ENBW = 1.5 (Hann).
 *
 * Broadband measures (on the full-resolution PSD, before any averaging of bins):
 *   broadband_share  the share of power outside the harmonic bands |f - m f_force| <=
 *                    w df, m = 0, 1, 2, ... (w = harmonic_bins): 0 for a signal periodic
 *                    with the forcing's period, near 1 for noise. A subharmonic orbit
 *                    (period 2 T, 4 T) puts power at f_force / 2, ... and so counts as
 *                    off-harmonic: the share measures "not T-periodic". Hence also
 *   order_share[q-1] the same with the bands around m f_force / q, q = 1 .. 4: near 0
 *                    for a q T-periodic signal (or one of period dividing q T), large
 *                    for a continuous spectrum while the bands cover little of the axis;
 *                    order_resolved[q-1] = 1 when they cover at most half of it
 *                    (f_force / (q df) >= 4 w).
 *   flatness         geometric mean / arithmetic mean of P over the bins with
 *                    flat_lo <= f_k <= flat_hi and f_k > 0: 1 for a flat spectrum, 0 when
 *                    any bin there is exactly 0 (a line spectrum gives ~0).
 *
 * The PSD may be averaged down to at most max_bins values (groups of g adjacent bins,
 * the last group possibly shorter; f is the mean frequency of a group): the mean of a
 * group times its width keeps sum P df = var.
 *
 * Ownership: gb_spectrum_run fills a caller-owned gb_spectrum; free its arrays with
 * gb_spectrum_clear (safe on a zeroed or cleared struct). Thread-safe: no shared state.
 */
#ifndef GB_SPECTRUM_H
#define GB_SPECTRUM_H

#include <stddef.h>

#include "core/status.h"

#define GB_SPECTRUM_WINDOW_ENBW 1.5      /* Hann: equivalent noise bandwidth in bins */
#define GB_SPECTRUM_MIN_SEGMENT 64       /* least samples per segment */
#define GB_SPECTRUM_MAX_SAMPLES 4194304  /* 2^22 samples: 32 MB of signal at most */
#define GB_SPECTRUM_ORDERS 4             /* subharmonic orders q = 1 .. 4 of order_share */

typedef struct gb_spectrum_opts {
	size_t segments;       /* K >= 1 */
	double overlap;        /* requested overlap of adjacent segments, [0, 0.95] */
	double f_force;        /* forcing frequency (cycles per time unit), > 0: the grid
				* of the harmonic bands and the unit of f_eta */
	double harmonic_bins;  /* w: half width of a harmonic band, in bins, >= 0 */
	double flat_lo;        /* band of the flatness, cycles per time unit */
	double flat_hi;        /* (bins with flat_lo <= f <= flat_hi, f > 0) */
	size_t max_bins;       /* most PSD values returned, >= 2 */
} gb_spectrum_opts;

typedef struct gb_spectrum {
	size_t n_samples;         /* n: samples of the signal */
	double dt;                /* their spacing */
	double mean;              /* removed before the transform */
	double variance;          /* (1/n) sum (x - mean)^2 = sum P df */
	size_t segments;          /* K */
	size_t seg_len;           /* L */
	size_t hop;               /* S (0 when K = 1) */
	double overlap;           /* the overlap used, 1 - S / L (0 when K = 1) */
	double df;                /* bin width 1 / (L dt) */
	double f_nyquist;         /* 1 / (2 dt) */
	double f_force;           /* as given */
	double scale;             /* var / sum P_raw df (1 when var = 0) */
	size_t n_full;            /* bins of the full-resolution PSD, floor(L / 2) + 1 */
	size_t group;             /* bins averaged into each returned value (1: none) */
	size_t n_bins;            /* values returned */
	double *f;                /* n_bins frequencies, cycles per time unit */
	double *f_eta;            /* n_bins frequencies in units of f_force */
	double *psd;              /* n_bins PSD values (signal units^2 per cycle per time) */
	double harmonic_bins;     /* w, as given */
	size_t n_harmonics;       /* harmonic bands m = 0 .. n_harmonics - 1 below Nyquist */
	double broadband_share;   /* share of the power outside the harmonic bands */
	double order_share[GB_SPECTRUM_ORDERS];  /* the same around m f_force / q */
	int order_resolved[GB_SPECTRUM_ORDERS];  /* f_force / (q df) >= 4 w */
	double upper_share;       /* share of the power above f_nyquist / 2: an aliasing
				   * hint (power there suggests power beyond Nyquist) */
	double flat_lo, flat_hi;  /* the flatness band, as used (flat_hi clipped to Nyquist) */
	size_t flat_count;        /* bins in it */
	double flatness;          /* geometric / arithmetic mean of P over the band */
} gb_spectrum;

/*
 * The segment plan for n samples: L and S as described above. GB_EINVAL (field
 * "segments") when L would be below GB_SPECTRUM_MIN_SEGMENT, or "overlap" when overlap is
 * outside [0, 0.95], or "segments" when K = 0.
 */
gb_status gb_spectrum_plan(size_t n, size_t segments, double overlap, size_t *seg_len,
			   size_t *hop, gb_error *err);

/*
 * Welch's PSD of x[0..n-1] (spacing dt > 0) and its broadband measures. Returns GB_OK;
 * GB_EINVAL for bad options (err->field names the option: "segments", "overlap",
 * "f_force", "harmonic_bins", "max_bins", "dt", "samples") or a non-finite sample
 * ("samples"); GB_ENOMEM. Allocates L + n_bins-sized work arrays, no more; on failure s
 * holds nothing to free.
 */
gb_status gb_spectrum_run(const double *x, size_t n, double dt, const gb_spectrum_opts *o,
			  gb_spectrum *s, gb_error *err);

void gb_spectrum_clear(gb_spectrum *s);

#endif
