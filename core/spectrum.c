/*
 * spectrum.c: Welch's power spectral density with a Hann window, scaled by Parseval,
 * and the broadband share and spectral flatness (see spectrum.h for the formulas).
 *
 * Work: one wavetable and workspace of GSL's mixed-radix real FFT for the segment length
 * L, a segment buffer and the window (L doubles each) and an accumulator of
 * floor(L / 2) + 1 doubles. L is 5-smooth so every factor is one of GSL's fast radices
 * (2, 3, 4, 5): a large prime factor would make the transform O(L^2).
 */
#include "core/spectrum.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_errno.h>
#include <gsl/gsl_fft_real.h>

#define GB_SPECTRUM_OVERLAP_MAX 0.95

/* The largest 2^a 3^b 5^c <= n (n >= 1). */
static size_t smooth_floor(size_t n)
{
	size_t best = 1, p2, p3, p5;

	for (p5 = 1; p5 <= n; p5 *= 5)
		for (p3 = p5; p3 <= n; p3 *= 3) {
			for (p2 = p3; p2 <= n / 2; p2 *= 2)
				;
			if (p2 > best)
				best = p2;
			if (p3 > n / 3)
				break;
		}
	return best;
}

gb_status gb_spectrum_plan(size_t n, size_t segments, double overlap, size_t *seg_len,
			   size_t *hop, gb_error *err)
{
	double room;
	size_t L, S;

	if (segments < 1)
		return gb_error_set(err, GB_EINVAL, "segments", "segments must be at least 1");
	if (!(overlap >= 0 && overlap <= GB_SPECTRUM_OVERLAP_MAX))
		return gb_error_set(err, GB_EINVAL, "overlap", "overlap must be in [0, %g]",
				    GB_SPECTRUM_OVERLAP_MAX);
	room = (double)n / (1.0 + (double)(segments - 1) * (1.0 - overlap));
	L = room >= 1 ? smooth_floor((size_t)room) : 0;
	if (L < GB_SPECTRUM_MIN_SEGMENT)
		return gb_error_set(err, GB_EINVAL, "segments", "%zu samples in %zu segments "
				    "(overlap %g) leave %.0f samples per segment, fewer than %d",
				    n, segments, overlap, floor(room), GB_SPECTRUM_MIN_SEGMENT);
	S = segments > 1 ? (n - L) / (segments - 1) : 0;
	if (S > L)
		S = L;
	*seg_len = L;
	*hop = S;
	return GB_OK;
}

void gb_spectrum_clear(gb_spectrum *s)
{
	if (s == NULL)
		return;
	free(s->f);
	free(s->f_eta);
	free(s->psd);
	memset(s, 0, sizeof *s);
}

static gb_status check_opts(const double *x, size_t n, double dt, const gb_spectrum_opts *o,
			    gb_error *err)
{
	size_t i;

	if (n > GB_SPECTRUM_MAX_SAMPLES)
		return gb_error_set(err, GB_EINVAL, "samples", "at most %d samples",
				    GB_SPECTRUM_MAX_SAMPLES);
	if (!(dt > 0) || !isfinite(dt))
		return gb_error_set(err, GB_EINVAL, "dt", "the sampling interval must be > 0");
	if (!(o->f_force > 0) || !isfinite(o->f_force))
		return gb_error_set(err, GB_EINVAL, "f_force", "the forcing frequency must be > 0");
	if (!(o->harmonic_bins >= 0) || !isfinite(o->harmonic_bins))
		return gb_error_set(err, GB_EINVAL, "harmonic_bins",
				    "the harmonic band's half width must be >= 0");
	if (o->max_bins < 2)
		return gb_error_set(err, GB_EINVAL, "max_bins", "max_bins must be at least 2");
	for (i = 0; i < n; i++)
		if (!isfinite(x[i]))
			return gb_error_set(err, GB_EINVAL, "samples", "sample %zu is not finite", i);
	return GB_OK;
}

/*
 * Accumulate sum over segments of |X_k|^2 into acc[0..L/2] (the Hann-windowed FFT of
 * each segment minus mean), and U = sum w^2. buf and win hold L doubles each.
 */
static gb_status welch_accumulate(const double *x, double mean, size_t L, size_t S,
				  size_t K, double *buf, double *win, double *acc, double *U)
{
	gsl_fft_real_wavetable *wt = gsl_fft_real_wavetable_alloc(L);
	gsl_fft_real_workspace *ws = gsl_fft_real_workspace_alloc(L);
	size_t seg, j, nb = L / 2 + 1;
	gb_status rc = GB_ENOMEM;

	if (wt == NULL || ws == NULL)
		goto cleanup;
	*U = 0;
	for (j = 0; j < L; j++) {
		win[j] = 0.5 * (1 - cos(2 * M_PI * (double)j / (double)L));
		*U += win[j] * win[j];
	}
	memset(acc, 0, nb * sizeof *acc);
	for (seg = 0; seg < K; seg++) {
		const double *xs = x + seg * S;

		for (j = 0; j < L; j++)
			buf[j] = win[j] * (xs[j] - mean);
		if (gsl_fft_real_transform(buf, 1, L, wt, ws) != GSL_SUCCESS) {
			rc = GB_EINTERNAL;
			goto cleanup;
		}
		/* Half-complex order: buf[0] = Re X_0, (buf[2k-1], buf[2k]) = X_k, and for
		 * even L, buf[L-1] = Re X_{L/2}. */
		acc[0] += buf[0] * buf[0];
		for (j = 1; 2 * j < L; j++)
			acc[j] += buf[2 * j - 1] * buf[2 * j - 1] + buf[2 * j] * buf[2 * j];
		if (L % 2 == 0)
			acc[L / 2] += buf[L - 1] * buf[L - 1];
	}
	rc = GB_OK;
cleanup:
	gsl_fft_real_workspace_free(ws);
	gsl_fft_real_wavetable_free(wt);
	return rc;
}

/*
 * Broadband shares: the power outside |k - m P / q| <= w (P = f_force / df) over the
 * total, for each subharmonic order q = 1 .. GB_SPECTRUM_ORDERS; q = 1 is the share.
 */
static void broadband(const double *psd, size_t nb, double P, double w, gb_spectrum *s)
{
	double total = 0, upper = 0;
	size_t k;
	int q;

	for (k = 0; k < nb; k++) {
		total += psd[k];
		if (2 * k > nb - 1)
			upper += psd[k];
	}
	s->upper_share = total > 0 ? upper / total : 0;
	for (q = 1; q <= GB_SPECTRUM_ORDERS; q++) {
		double Pq = P / q, off = 0;

		for (k = 0; k < nb; k++) {
			double m = floor((double)k / Pq + 0.5);

			if (fabs((double)k - m * Pq) > w)
				off += psd[k];
		}
		s->order_share[q - 1] = total > 0 ? off / total : 0;
		s->order_resolved[q - 1] = Pq >= 4 * w;
	}
	s->broadband_share = s->order_share[0];
	s->n_harmonics = (size_t)floor(((double)(nb - 1) + w) / P) + 1;
}

/* Flatness over lo <= f_k <= hi, f_k > 0: exp(mean log P) / mean P; 0 if some P is 0. */
static void flatness(const double *psd, size_t nb, double df, gb_spectrum *s)
{
	double lsum = 0, sum = 0;
	size_t k, count = 0;
	int zero = 0;

	for (k = 1; k < nb; k++) {
		double f = (double)k * df;

		if (f < s->flat_lo || f > s->flat_hi)
			continue;
		count++;
		sum += psd[k];
		if (psd[k] < DBL_MIN)
			zero = 1;
		else
			lsum += log(psd[k]);
	}
	s->flat_count = count;
	s->flatness = count == 0 || zero || !(sum > 0)
		      ? 0 : exp(lsum / (double)count) / (sum / (double)count);
}

/* The returned arrays: groups of s->group adjacent bins averaged. */
static gb_status downsample(const double *psd, size_t nb, double df, gb_spectrum *s)
{
	size_t g = (nb + s->n_bins - 1) / s->n_bins, i, k;

	s->group = g;
	s->n_bins = (nb + g - 1) / g;
	s->f = malloc(s->n_bins * sizeof *s->f);
	s->f_eta = malloc(s->n_bins * sizeof *s->f_eta);
	s->psd = malloc(s->n_bins * sizeof *s->psd);
	if (s->f == NULL || s->f_eta == NULL || s->psd == NULL)
		return GB_ENOMEM;
	for (i = 0; i < s->n_bins; i++) {
		size_t k0 = i * g, k1 = k0 + g < nb ? k0 + g : nb;
		double fs = 0, ps = 0;

		for (k = k0; k < k1; k++) {
			fs += (double)k * df;
			ps += psd[k];
		}
		s->f[i] = fs / (double)(k1 - k0);
		s->f_eta[i] = s->f[i] / s->f_force;
		s->psd[i] = ps / (double)(k1 - k0);
	}
	return GB_OK;
}

gb_status gb_spectrum_run(const double *x, size_t n, double dt, const gb_spectrum_opts *o,
			  gb_spectrum *s, gb_error *err)
{
	double *buf = NULL, *acc = NULL, mean = 0, var = 0, U = 0, raw = 0;
	size_t L, S, nb, i;
	gb_status rc;

	memset(s, 0, sizeof *s);
	rc = check_opts(x, n, dt, o, err);
	if (rc != GB_OK)
		return rc;
	rc = gb_spectrum_plan(n, o->segments, o->overlap, &L, &S, err);
	if (rc != GB_OK)
		return rc;
	nb = L / 2 + 1;
	buf = malloc(2 * L * sizeof *buf);    /* segment, then window */
	acc = malloc(nb * sizeof *acc);
	if (buf == NULL || acc == NULL) {
		rc = gb_error_set(err, GB_ENOMEM, "", "out of memory for a %zu-point FFT", L);
		goto fail;
	}
	for (i = 0; i < n; i++)
		mean += x[i];
	mean /= (double)n;
	for (i = 0; i < n; i++)
		var += (x[i] - mean) * (x[i] - mean);
	var /= (double)n;
	rc = welch_accumulate(x, mean, L, S, o->segments, buf, buf + L, acc, &U);
	if (rc != GB_OK) {
		rc = gb_error_set(err, rc, "", "the FFT of %zu points failed", L);
		goto fail;
	}
	s->n_samples = n;
	s->dt = dt;
	s->mean = mean;
	s->variance = var;
	s->segments = o->segments;
	s->seg_len = L;
	s->hop = S;
	s->overlap = o->segments > 1 ? 1 - (double)S / (double)L : 0;
	s->df = 1 / ((double)L * dt);
	s->f_nyquist = 0.5 / dt;
	s->f_force = o->f_force;
	s->n_full = nb;
	s->harmonic_bins = o->harmonic_bins;
	/* P_raw, then the Parseval scale. */
	for (i = 0; i < nb; i++) {
		double c = (i == 0 || (L % 2 == 0 && i == L / 2)) ? 1 : 2;

		acc[i] *= c * dt / ((double)o->segments * U);
		raw += acc[i] * s->df;
	}
	s->scale = var > 0 && raw > 0 ? var / raw : 1;
	for (i = 0; i < nb; i++)
		acc[i] *= s->scale;
	broadband(acc, nb, o->f_force / s->df, o->harmonic_bins, s);
	s->flat_lo = o->flat_lo;
	s->flat_hi = fmin(o->flat_hi, s->f_nyquist);
	flatness(acc, nb, s->df, s);
	s->n_bins = o->max_bins < nb ? o->max_bins : nb;
	rc = downsample(acc, nb, s->df, s);
	if (rc != GB_OK) {
		rc = gb_error_set(err, rc, "", "out of memory for %zu spectrum bins", s->n_bins);
		goto fail;
	}
	free(buf);
	free(acc);
	return GB_OK;
fail:
	free(buf);
	free(acc);
	gb_spectrum_clear(s);
	return rc;
}
