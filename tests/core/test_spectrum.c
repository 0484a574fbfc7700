/*
 * test_spectrum.c: Welch's PSD (core/spectrum.c) and the simulate run's spectrum.
 * References and tolerances:
 *   - a sinusoid A sin(2 pi f0 t) with f0 on bin k0 (an integer number of cycles per
 *     segment): the Hann-windowed DFT puts it into bins k0 - 1, k0, k0 + 1 with weights
 *     1/4, 1, 1/4, so P(f0) df ENBW = A^2 / 2 with ENBW = 1.5; checked to 1e-3 relative
 *     (it holds to round-off), the raw density scaling needs no Parseval correction there
 *     (scale = 1 to 1e-12); off-bin (k0 + 0.37) the +-3 bins around the peak hold A^2 / 2
 *     to 1e-3 (Hann leakage beyond 3 bins is ~1e-4 of the power);
 *   - Parseval: sum P df = variance of the mean-removed signal, to 1e-12 relative, on
 *     pseudo-random data for several sizes (prime n too), segment counts and overlaps,
 *     and after averaging bins down to max_bins;
 *   - white noise: the flatness of a Welch estimate (K = 8 segments, 50% overlap) is
 *     about exp(E ln(chi2_nu / nu)) ~ exp(-1 / nu) for nu ~ 15 .. 30 dof, 0.93 .. 0.97
 *     (measured 0.935); checked > 0.9;
 *   - linearity: PSD(a x) = a^2 PSD(x) (1e-12 relative), and for two sinusoids whose
 *     main lobes do not overlap PSD(x + y) = PSD(x) + PSD(y) bin by bin (cross terms are
 *     zero), to 1e-12 of the peak;
 *   - dynamics (paper's parameters, from (1, 3, 0), dop853 rtol 1e-10, transient 200 T,
 *     t_end 2200 T, 256 samples per period): thresholds from the measured values printed
 *     below, with margins of 10x or more; the gamma = 3.03 case is measured and printed,
 *     not asserted (the paper's Fig. 8 calls it chaotic).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/simulate.h"
#include "core/spectrum.h"
#include "tests/test.h"

/* xorshift64*: uniform in [-1, 1), the same sequence on every run. */
static double rand_uniform(uint64_t *s)
{
	*s ^= *s >> 12;
	*s ^= *s << 25;
	*s ^= *s >> 27;
	return (double)((*s * 2685821657736338717ULL) >> 11) / 4503599627370496.0 - 1.0;
}

static gb_spectrum_opts opts_init(size_t segments, double overlap)
{
	gb_spectrum_opts o;

	o.segments = segments;
	o.overlap = overlap;
	o.f_force = 0.1;
	o.harmonic_bins = 3;
	o.flat_lo = 0;
	o.flat_hi = INFINITY;
	o.max_bins = (size_t)1 << 24;
	return o;
}

/* n = 18432, K = 8, overlap 0.5: L = 4096, S = 2048 exactly. */
#define SIN_N 18432
#define SIN_L 4096
#define SIN_DT 0.1

static void fill_sine(double *x, size_t n, double A, double bin, double phase)
{
	size_t i;

	for (i = 0; i < n; i++)
		x[i] = A * sin(2 * M_PI * bin * (double)i / SIN_L + phase);
}

static void check_sinusoid(void)
{
	double *x = malloc(SIN_N * sizeof *x), A = 1.7, lobe = 0;
	gb_spectrum_opts o = opts_init(8, 0.5);
	gb_spectrum s;
	size_t k, kmax = 0;

	fill_sine(x, SIN_N, A, 300, 0.3);
	GB_CHECK(gb_spectrum_run(x, SIN_N, SIN_DT, &o, &s, NULL) == GB_OK, "sinusoid runs");
	GB_CHECK(s.seg_len == SIN_L && s.hop == SIN_L / 2 && s.n_full == SIN_L / 2 + 1 &&
		 s.group == 1, "plan L = 4096, S = 2048, no averaging");
	GB_CHECK_REL(s.df, 1 / (SIN_L * SIN_DT), 1e-15, "df = 1 / (L dt)");
	GB_CHECK_REL(s.f_nyquist, 0.5 / SIN_DT, 1e-15, "Nyquist = 1 / (2 dt)");
	for (k = 0; k < s.n_bins; k++)
		if (s.psd[k] > s.psd[kmax])
			kmax = k;
	GB_CHECK(kmax == 300, "peak at bin 300 (got %zu)", kmax);
	GB_CHECK_REL(s.f[300], 300 * s.df, 1e-15, "f of the peak");
	GB_CHECK_REL(s.psd[300] * s.df * GB_SPECTRUM_WINDOW_ENBW, A * A / 2, 1e-3,
		     "peak P df ENBW = A^2 / 2 (Hann, bin-centred)");
	GB_CHECK_REL(s.scale, 1.0, 1e-12, "bin-centred: no Parseval correction");
	GB_CHECK_REL(s.f_eta[300], s.f[300] / 0.1, 1e-15, "f_eta = f / f_force");
	printf("sinusoid A = 1.7 on bin 300: P df 1.5 / (A^2/2) - 1 = %.3g, scale - 1 = %.3g\n",
	       s.psd[300] * s.df * 1.5 / (A * A / 2) - 1, s.scale - 1);
	gb_spectrum_clear(&s);

	fill_sine(x, SIN_N, A, 300.37, 1.1);
	GB_CHECK(gb_spectrum_run(x, SIN_N, SIN_DT, &o, &s, NULL) == GB_OK, "off-bin runs");
	for (k = 297; k <= 303; k++)
		lobe += s.psd[k] * s.df;
	printf("sinusoid off-bin (300.37): +-3 bins hold %.6f of A^2/2, scale %.6f\n",
	       lobe / (A * A / 2), s.scale);
	GB_CHECK_REL(lobe, A * A / 2, 1e-3, "off-bin: the main lobe +-3 bins holds A^2 / 2");
	gb_spectrum_clear(&s);
	free(x);
}

static double psd_integral(const gb_spectrum *s)
{
	double sum = 0;
	size_t i;

	/* Averaged bins: each value stands for `group` bins (the last for the rest). */
	for (i = 0; i < s->n_bins; i++) {
		size_t w = i + 1 < s->n_bins ? s->group : s->n_full - i * s->group;

		sum += s->psd[i] * (double)w * s->df;
	}
	return sum;
}

static void check_parseval(void)
{
	static const size_t sizes[] = {10007, 65536, 100000, 4096};
	static const size_t segs[] = {8, 1, 5, 16};
	static const double ovl[] = {0.5, 0, 0.75, 0.3};
	uint64_t seed = 0x1234567887654321ULL;
	size_t c, i;

	for (c = 0; c < 4; c++) {
		size_t n = sizes[c];
		double *x = malloc(n * sizeof *x), mean = 0, var = 0, y = 0;
		gb_spectrum_opts o = opts_init(segs[c], ovl[c]);
		gb_spectrum s;

		for (i = 0; i < n; i++) {
			y = 0.9 * y + rand_uniform(&seed);   /* red noise plus an offset */
			x[i] = 3.0 + y;
			mean += x[i];
		}
		mean /= (double)n;
		for (i = 0; i < n; i++)
			var += (x[i] - mean) * (x[i] - mean);
		var /= (double)n;
		GB_CHECK(gb_spectrum_run(x, n, 0.01, &o, &s, NULL) == GB_OK, "random %zu", n);
		GB_CHECK_REL(psd_integral(&s), var, 1e-12, "Parseval, n = %zu, K = %zu, "
			     "overlap %g", n, segs[c], ovl[c]);
		GB_CHECK_REL(s.variance, var, 1e-12, "variance reported");
		printf("Parseval n = %zu K = %zu overlap %g (used %.4f, L = %zu): "
		       "sum P df / var - 1 = %.3g, Welch scale %.4f\n", n, segs[c], ovl[c],
		       s.overlap, s.seg_len, psd_integral(&s) / var - 1, s.scale);
		/* The raw density scaling is right on average: red noise, 1 to 8 segments. */
		GB_CHECK_REL(s.scale, 1.0, 0.2, "raw Welch integral within 20%% of the variance");
		gb_spectrum_clear(&s);
		o.max_bins = 100;
		GB_CHECK(gb_spectrum_run(x, n, 0.01, &o, &s, NULL) == GB_OK, "averaged bins");
		GB_CHECK(s.n_bins <= 100 && s.group > 1, "at most 100 values (%zu, group %zu)",
			 s.n_bins, s.group);
		GB_CHECK_REL(psd_integral(&s), var, 1e-12, "Parseval after averaging, n = %zu", n);
		gb_spectrum_clear(&s);
		free(x);
	}
}

static void check_white_noise(void)
{
	size_t n = (size_t)1 << 18, i;
	double *x = malloc(n * sizeof *x);
	gb_spectrum_opts o = opts_init(8, 0.5);
	uint64_t seed = 0xDEADBEEFCAFEF00DULL;
	gb_spectrum s;

	for (i = 0; i < n; i++)
		x[i] = rand_uniform(&seed);
	GB_CHECK(gb_spectrum_run(x, n, 1.0, &o, &s, NULL) == GB_OK, "white noise runs");
	printf("white noise (2^18, K = 8, 50%%): flatness %.4f over %zu bins, broadband share "
	       "%.4f, upper-half share %.4f\n", s.flatness, s.flat_count, s.broadband_share,
	       s.upper_share);
	GB_CHECK(s.flatness > 0.9 && s.flatness <= 1, "white noise is flat (> 0.9): %.4f",
		 s.flatness);
	/* Bands of 7 bins every f_force / df = 2913 bins: 0.24% of the axis is harmonic. */
	GB_CHECK(s.broadband_share > 0.99, "white noise is broadband: %.4f", s.broadband_share);
	GB_CHECK_ABS(s.upper_share, 0.5, 0.02, "half of white noise above Nyquist / 2");
	gb_spectrum_clear(&s);
	free(x);
}

static void check_linearity(void)
{
	double *x = malloc(SIN_N * sizeof *x), *y = malloc(SIN_N * sizeof *y);
	double *z = malloc(SIN_N * sizeof *z), peak = 0, emax = 0, escale = 0;
	gb_spectrum_opts o = opts_init(8, 0.5);
	gb_spectrum a, b, c, d;
	size_t i;

	fill_sine(x, SIN_N, 1.0, 200, 0.2);
	fill_sine(y, SIN_N, 0.3, 900, 2.0);
	for (i = 0; i < SIN_N; i++)
		z[i] = x[i] + y[i];
	GB_CHECK(gb_spectrum_run(x, SIN_N, SIN_DT, &o, &a, NULL) == GB_OK &&
		 gb_spectrum_run(y, SIN_N, SIN_DT, &o, &b, NULL) == GB_OK &&
		 gb_spectrum_run(z, SIN_N, SIN_DT, &o, &c, NULL) == GB_OK, "three runs");
	for (i = 0; i < a.n_bins; i++) {
		peak = fmax(peak, c.psd[i]);
		emax = fmax(emax, fabs(c.psd[i] - a.psd[i] - b.psd[i]));
	}
	GB_CHECK_ABS(emax, 0.0, 1e-12 * peak, "PSD(x + y) = PSD(x) + PSD(y), disjoint lobes");
	for (i = 0; i < SIN_N; i++)
		z[i] = -2.5 * x[i];
	GB_CHECK(gb_spectrum_run(z, SIN_N, SIN_DT, &o, &d, NULL) == GB_OK, "scaled run");
	for (i = 0; i < a.n_bins; i++)
		escale = fmax(escale, fabs(d.psd[i] - 6.25 * a.psd[i]));
	GB_CHECK_ABS(escale, 0.0, 1e-12 * 6.25 * peak, "PSD(a x) = a^2 PSD(x)");
	printf("linearity: sum error %.3g, scaling error %.3g (peak %.3g)\n", emax, escale, peak);
	gb_spectrum_clear(&a);
	gb_spectrum_clear(&b);
	gb_spectrum_clear(&c);
	gb_spectrum_clear(&d);
	free(x);
	free(y);
	free(z);
}

static void check_bad_input(void)
{
	double x[1000] = {0};
	gb_spectrum_opts o = opts_init(8, 0.5);
	gb_spectrum s;
	gb_error err;

	GB_CHECK(gb_spectrum_run(x, 200, 1.0, &o, &s, &err) == GB_EINVAL &&
		 strcmp(err.field, "segments") == 0, "200 samples in 8 segments: too short");
	o.segments = 1;
	o.overlap = 1;
	GB_CHECK(gb_spectrum_run(x, 1000, 1.0, &o, &s, &err) == GB_EINVAL &&
		 strcmp(err.field, "overlap") == 0, "overlap 1 refused");
	o.overlap = 0;
	x[10] = NAN;
	GB_CHECK(gb_spectrum_run(x, 1000, 1.0, &o, &s, &err) == GB_EINVAL &&
		 strcmp(err.field, "samples") == 0 && s.psd == NULL, "NaN sample refused");
	x[10] = 0;
	/* A constant signal: zero variance, zero PSD, shares and flatness 0 (finite). */
	GB_CHECK(gb_spectrum_run(x, 1000, 1.0, &o, &s, &err) == GB_OK && s.variance == 0 &&
		 s.broadband_share == 0 && s.flatness == 0 && s.psd[0] == 0, "constant signal");
	gb_spectrum_clear(&s);
	gb_spectrum_clear(&s);   /* twice: a no-op */
}

static void sim_init(gb_simulate_spec *s, double gamma, double tr, double te)
{
	double T;

	memset(s, 0, sizeof *s);
	gb_model_init_paper(&s->model);
	s->model.gamma = gamma;
	s->initial[0] = 1;
	s->initial[1] = 3;
	s->initial[2] = 0;
	T = gb_model_period(&s->model);
	s->transient = tr * T;
	s->t_end = te * T;
	s->method = &gb_stepper_dop853;
	s->ode.rtol = 1e-10;
	s->ode.atol = 1e-12;
	s->max_points = 100;
	s->estimate = GB_ESTIMATE_NONE;
	s->spectrum.component = 2;
	s->spectrum.segments = GB_SPECTRUM_SEGMENTS_DEFAULT;
	s->spectrum.overlap = GB_SPECTRUM_OVERLAP_DEFAULT;
	s->spectrum.max_bins = GB_SPECTRUM_MAX_BINS_DEFAULT;
	s->spectrum.samples = gb_simulate_spectrum_default_samples(s);
}

/* Run and print the spectrum's numbers; 0 on failure. */
static int sim_run(const gb_simulate_spec *s, const char *what, gb_simulate_result *r)
{
	gb_error err;
	const gb_spectrum *p = &r->spectrum;

	if (gb_simulate_run(s, NULL, NULL, r, &err) != GB_OK) {
		GB_CHECK(0, "%s: %s", what, err.msg);
		return 0;
	}
	printf("%s: gamma %.2f, [%.0f T, %.0f T], beta_dot, n %zu, dt %.4f, Nyquist %.1f "
	       "eta/2pi, df %.5f eta/2pi: broadband share %.3g (orders 2, 3, 4: %.3g %.3g "
	       "%.3g), flatness %.3g over %zu bins, upper-half share %.2g, scale %.5f; last "
	       "section (%.5f, %.5f, %.5f)\n", what, s->model.gamma,
	       s->transient / gb_model_period(&s->model), s->t_end / gb_model_period(&s->model),
	       p->n_samples, p->dt, p->f_nyquist / p->f_force, p->df / p->f_force,
	       p->broadband_share, p->order_share[1], p->order_share[2], p->order_share[3],
	       p->flatness, p->flat_count, p->upper_share, p->scale,
	       r->section_x[3 * (r->n_section - 1)], r->section_x[3 * (r->n_section - 1) + 1],
	       r->section_x[3 * (r->n_section - 1) + 2]);
	return 1;
}

static void check_dynamics(void)
{
	gb_simulate_spec s;
	gb_simulate_result r, q;
	gb_error err;
	size_t i;
	int same = 1;

	/* gamma = 2.7: a 2T orbit (the section alternates between two points, beta stays
	 * bounded); its lines sit on the harmonics of eta / (4 pi), half of them off the
	 * forcing's: measured share 0.914, order-2 share 6e-5 (1e-3 at 64 samples per
	 * period, from aliasing) -> check < 0.01; flatness 3e-10 -> check < 1e-3. */
	sim_init(&s, 2.7, 200, 2200);
	if (sim_run(&s, "periodic 2T", &r)) {
		GB_CHECK(r.has_spectrum && r.spectrum.order_resolved[1], "spectrum made");
		GB_CHECK(r.spectrum.order_share[1] < 0.01, "2T orbit: order-2 share near 0 (%.3g)",
			 r.spectrum.order_share[1]);
		GB_CHECK(r.spectrum.broadband_share > 0.5, "2T orbit: half its lines are "
			 "subharmonic, off the forcing's harmonics (%.3g)", r.spectrum.broadband_share);
		GB_CHECK(r.spectrum.flatness < 1e-3, "line spectrum: flatness near 0 (%.3g)",
			 r.spectrum.flatness);
		/* Sampling the spectrum does not change the integration. */
		q = r;
		memset(&r, 0, sizeof r);
		s.spectrum.samples = 0;
		GB_CHECK(gb_simulate_run(&s, NULL, NULL, &r, &err) == GB_OK && !r.has_spectrum,
			 "run without spectrum");
		for (i = 0; i < 3 * r.n_section && i < 3 * q.n_section; i++)
			same = same && r.section_x[i] == q.section_x[i];
		for (i = 0; i < 3 * r.n; i++)
			same = same && r.x[i] == q.x[i];
		GB_CHECK(same && r.n_section == q.n_section && r.stats.accepted == q.stats.accepted,
			 "same steps, section and samples with and without the spectrum");
		/* dop853 computes its dense stages (3 RHS) once per step that is sampled. */
		printf("RHS evaluations: %lu without, %lu with the spectrum's dense output\n",
		       r.stats.nfe, q.stats.nfe);
		GB_CHECK(q.stats.nfe >= r.stats.nfe && q.stats.nfe <= r.stats.nfe +
			 3 * q.stats.accepted, "dense stages: at most 3 RHS per step more");
		gb_simulate_result_clear(&q);
		gb_simulate_result_clear(&r);
	}
	/* gamma = 2.9: a rotating 1T orbit (beta falls by 2 pi per period): measured share
	 * 6e-5 (Hann leakage of off-bin lines beyond +-3 bins) -> check < 0.01. */
	sim_init(&s, 2.9, 200, 2200);
	if (sim_run(&s, "periodic 1T", &r)) {
		GB_CHECK(r.spectrum.broadband_share < 0.01, "1T orbit: share near 0 (%.3g)",
			 r.spectrum.broadband_share);
		GB_CHECK(r.spectrum.flatness < 1e-3, "1T orbit: flatness near 0 (%.3g)",
			 r.spectrum.flatness);
		gb_simulate_result_clear(&r);
	}
	/* gamma = 2.6: chaos (no period up to 16 on the section, irregular rotations):
	 * measured share 0.964, orders 2..4 0.87 .. 0.96, flatness 0.59 -> check > 0.5,
	 * > 0.5, > 0.1. */
	sim_init(&s, 2.6, 200, 2200);
	if (sim_run(&s, "chaotic", &r)) {
		GB_CHECK(r.spectrum.broadband_share > 0.5, "chaos: share large (%.3g)",
			 r.spectrum.broadband_share);
		for (i = 1; i < GB_SPECTRUM_ORDERS; i++)
			GB_CHECK(r.spectrum.order_share[i] > 0.5, "chaos: order-%zu share large "
				 "(%.3g)", i + 1, r.spectrum.order_share[i]);
		GB_CHECK(r.spectrum.flatness > 0.1, "chaos: flatness (%.3g)", r.spectrum.flatness);
		gb_simulate_result_clear(&r);
	}
	/* gamma = 3.03 (Fig. 8 of the paper): measured, not asserted. */
	sim_init(&s, 3.03, 2000, 4000);
	if (sim_run(&s, "paper Fig. 8", &r))
		gb_simulate_result_clear(&r);
}

static void check_request(void)
{
	gb_simulate_spec s;
	gb_simulate_result r;
	gb_error err;

	sim_init(&s, 2.7, 0, 20);
	s.spectrum.component = 3;
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &r, &err) == GB_EINVAL &&
		 strcmp(err.field, "output/spectrum/component") == 0, "component 3 refused");
	s.spectrum.component = 0;
	/* 20 T in 8 segments, 50%: 4.4 periods per segment, below 12. */
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &r, &err) == GB_EINVAL &&
		 strcmp(err.field, "output/spectrum/segments") == 0, "short segments: %s", err.msg);
	s.spectrum.segments = 1;
	GB_CHECK(gb_simulate_spectrum_check(&s, &err) == GB_OK, "one 20 T segment is fine");
	s.spectrum.samples = 100;
	GB_CHECK(gb_simulate_spectrum_check(&s, &err) == GB_EINVAL &&
		 strcmp(err.field, "output/spectrum/samples") == 0, "100 samples refused");
	s.spectrum.samples = 4096;
	s.spectrum.max_bins = 4;
	GB_CHECK(gb_simulate_spectrum_check(&s, &err) == GB_EINVAL &&
		 strcmp(err.field, "output/spectrum/max_bins") == 0, "max_bins 4 refused");
	s.spectrum.max_bins = 2048;
	GB_CHECK(gb_simulate_spectrum_default_samples(&s) == 8192,
		 "default samples: 256 per period over 20 T -> 5120 -> 8192");
	/* The error-targeted mode: the spectrum of the kept attempt. */
	s.target_error = 1e-6;
	GB_CHECK(gb_simulate_run(&s, NULL, NULL, &r, &err) == GB_OK && r.has_spectrum &&
		 r.spectrum.n_samples == 4096 && r.spectrum_x == NULL,
		 "error mode: spectrum made, samples freed");
	gb_simulate_result_clear(&r);
}

int main(void)
{
	check_sinusoid();
	check_parseval();
	check_white_noise();
	check_linearity();
	check_bad_input();
	check_request();
	check_dynamics();
	return gb_test_done();
}
