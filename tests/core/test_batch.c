/*
 * test_batch.c: the batched dop853 (core/batch.h) against the scalar one, and its
 * vector sin/cos against libm:
 *   - gb_batch_sincos within 2 ulp of libm's sin and cos (the measured maximum is
 *     printed; the reference is libm, itself within 1 ulp of the true value) on
 *     200000 points log-uniform in 1e-300 .. 1e5 of both signs, uniform in -2300 .. 2300
 *     (the range of beta and eta tau in 364 periods), the doubles next to k pi / 2 for
 *     k up to 60000, and exact libm results beyond 1e5 (the fallback); zero, huge and
 *     non-finite arguments;
 *   - every path the CPU supports (baseline, AVX2, AVX-512) gives bitwise the same
 *     sines and the same section points (no FMA contraction, same operations);
 *   - each lane's section points against gb_section_run with dop853 at the same
 *     tolerances (rtol 1e-10, atol 1e-12): gamma 2.9 alone (period 1, rotating) and
 *     12 lanes of gamma 2.9 .. 3.0 and 2.7 (period 2) at once, 300 + 64 periods. The
 *     lanes run gb_ode's controller with sines that differ from the scalar run's by
 *     an ulp or so, so they take the same steps until a near-threshold accept decision
 *     differs; after that they agree only to the global error of the tolerance. On
 *     these attracting orbits that is below 1e-7 (stated tolerance 1e-6, the section's
 *     period tolerance), and the period found on each lane is the scalar run's;
 *   - invalid input: a bad model, no lanes, a bad tolerance.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/batch.h"
#include "core/section.h"
#include "tests/test.h"

static double ulp_err(double got, double want)
{
	double u = nextafter(fabs(want), INFINITY) - fabs(want);

	if (got == want)
		return 0;
	return fabs(got - want) / u;
}

/* A deterministic generator: uniform in [0, 1). */
static double rnd(unsigned long long *st)
{
	*st = *st * 6364136223846793005ULL + 1442695040888963407ULL;
	return (double)(*st >> 11) * 0x1.0p-53;
}

static void check_sincos(void)
{
	enum { N = 200000 };
	double *x = malloc(4 * N * sizeof *x), *s = x + N, *c = x + 2 * N, *s2 = x + 3 * N;
	double emax = 0, ebig = 0;
	unsigned long long st = 12345;
	gb_batch_isa isa;
	size_t i;

	GB_CHECK(x != NULL, "memory");
	if (x == NULL)
		return;
	for (i = 0; i < N; i++) {
		if (i < N / 4)
			x[i] = (rnd(&st) < 0.5 ? -1 : 1) * pow(10.0, -300 + 305 * rnd(&st));
		else if (i < N / 2)
			x[i] = -2300 + 4600 * rnd(&st);
		else if (i < 3 * N / 4) {
			double k = floor(60000 * rnd(&st)), xk = k * M_PI_2;
			int j = (int)(8 * rnd(&st)) - 4;

			while (j > 0) { xk = nextafter(xk, INFINITY); j--; }
			while (j < 0) { xk = nextafter(xk, -INFINITY); j++; }
			x[i] = xk;
		} else
			x[i] = -1e5 + 2e5 * rnd(&st);
	}
	GB_CHECK(gb_batch_sincos(x, N, GB_BATCH_BASELINE, s, c) == GB_OK, "baseline sincos");
	for (i = 0; i < N; i++) {
		emax = fmax(emax, fmax(ulp_err(s[i], sin(x[i])), ulp_err(c[i], cos(x[i]))));
	}
	printf("sincos: max error against libm %.3f ulp over %d points\n", emax, N);
	GB_CHECK(emax <= 2.0, "sin/cos within 2 ulp of libm (%.3f)", emax);
	for (isa = GB_BATCH_AVX2; isa <= GB_BATCH_AVX512; isa++) {
		if (!gb_batch_isa_supported(isa)) {
			printf("sincos: %s not supported here, skipped\n", gb_batch_isa_str(isa));
			continue;
		}
		GB_CHECK(gb_batch_sincos(x, N, isa, s2, c) == GB_OK, "%s sincos",
			 gb_batch_isa_str(isa));
		GB_CHECK(memcmp(s, s2, N * sizeof *s) == 0, "%s sines bitwise the baseline's",
			 gb_batch_isa_str(isa));
	}
	{
		double xb[6] = { 0.0, -0.0, 1e6, -3.5e8, 1e300, INFINITY }, sb[6], cb[6];

		GB_CHECK(gb_batch_sincos(xb, 6, GB_BATCH_AUTO, sb, cb) == GB_OK, "edge sincos");
		GB_CHECK(sb[0] == 0 && cb[0] == 1 && signbit(sb[1]), "sin 0, cos 0, sin -0");
		for (i = 2; i < 5; i++) {
			ebig = fmax(ebig, fabs(sb[i] - sin(xb[i])) + fabs(cb[i] - cos(xb[i])));
		}
		GB_CHECK(ebig == 0, "beyond 1e5: libm exactly");
		GB_CHECK(isnan(sb[5]) && isnan(cb[5]), "sin, cos of infinity are NaN");
	}
	free(x);
}

/* Scalar reference: gb_section_run with dop853 at the same tolerances. */
static int scalar_run(const gb_model *m, const double x0[3], long tr, long ns, double rtol,
		      double atol, double *out, int *period)
{
	gb_section_spec s;
	gb_section_result r;

	memset(&s, 0, sizeof s);
	s.model = *m;
	memcpy(s.initial, x0, sizeof s.initial);
	s.transient_periods = tr;
	s.sample_periods = ns;
	s.method = &gb_stepper_dop853;
	s.ode.rtol = rtol;
	s.ode.atol = atol;
	if (gb_section_run(&s, NULL, NULL, &r, NULL) != GB_OK)
		return -1;
	memcpy(out, r.x, 3 * (size_t)ns * sizeof *out);
	*period = r.period;
	gb_section_result_clear(&r);
	return 0;
}

#define NL 12
#define TR 300
#define NS 64

static void check_lanes(void)
{
	gb_model m[NL];
	double x0[NL][3], *out, *ref, *alt;
	gb_batch_opts o = { 1e-10, 1e-12, GB_BATCH_BASELINE };
	gb_batch_stats st;
	gb_batch_isa isa;
	int l;

	out = malloc(3 * NL * NS * 3 * sizeof *out);
	GB_CHECK(out != NULL, "memory");
	if (out == NULL)
		return;
	ref = out + 3 * NL * NS;
	alt = ref + 3 * NL * NS;
	for (l = 0; l < NL; l++) {
		gb_model_init_paper(&m[l]);
		m[l].gamma = l < NL - 1 ? 2.9 + 0.01 * l : 2.7;
		x0[l][0] = 1;
		x0[l][1] = 3;
		x0[l][2] = 0;
	}
	/* gamma 2.9 alone: one lane, three idle ones */
	GB_CHECK(gb_batch_section_run(m, (const double (*)[3])x0, 1, TR, NS, &o, out, &st,
				      NULL) == GB_OK, "one lane");
	for (l = 0; l < NL; l++) {
		double d = 0;
		size_t i;
		int p;

		GB_CHECK(scalar_run(&m[l], x0[l], TR, NS, o.rtol, o.atol,
				    ref + 3 * NS * l, &p) == 0, "scalar run %d", l);
		if (l == 0) {
			for (i = 0; i < 3 * NS; i++)
				d = fmax(d, fabs(out[i] - ref[i]));
			printf("gamma 2.9 alone: max |batch - scalar| %.3g\n", d);
			GB_CHECK(d <= 1e-6, "gamma 2.9 alone: lane = scalar within 1e-6 (%.3g)", d);
		}
	}
	GB_CHECK(gb_batch_section_run(m, (const double (*)[3])x0, NL, TR, NS, &o, out, &st,
				      NULL) == GB_OK, "12 lanes");
	printf("12 lanes: %lu accepted, %lu rejected, %lu group steps (%s)\n", st.accepted,
	       st.rejected, st.group_steps, gb_batch_isa_str(st.isa));
	for (l = 0; l < NL; l++) {
		double d = 0, res;
		int pb, ps;
		size_t i;

		for (i = 0; i < 3 * NS; i++)
			d = fmax(d, fabs(out[3 * NS * l + i] - ref[3 * NS * l + i]));
		pb = gb_section_period(out + 3 * NS * l, NS, GB_SECTION_TOL_DEFAULT, &res);
		ps = gb_section_period(ref + 3 * NS * l, NS, GB_SECTION_TOL_DEFAULT, &res);
		printf("lane %2d gamma %.2f: period %d (scalar %d), max |batch - scalar| %.3g\n",
		       l, m[l].gamma, pb, ps, d);
		GB_CHECK(pb == ps, "lane %d: period %d = scalar %d", l, pb, ps);
		if (ps > 0)
			GB_CHECK(d <= 1e-6, "lane %d (gamma %.2f): batch = scalar within 1e-6 (%.3g)",
				 l, m[l].gamma, d);
	}
	for (isa = GB_BATCH_AVX2; isa <= GB_BATCH_AVX512; isa++) {
		gb_batch_opts oi = o;

		if (!gb_batch_isa_supported(isa)) {
			printf("lanes: %s not supported here, skipped\n", gb_batch_isa_str(isa));
			continue;
		}
		oi.isa = isa;
		GB_CHECK(gb_batch_section_run(m, (const double (*)[3])x0, NL, TR, NS, &oi, alt,
					      &st, NULL) == GB_OK, "%s run", gb_batch_isa_str(isa));
		GB_CHECK(memcmp(out, alt, 3 * NL * NS * sizeof *out) == 0,
			 "%s section points bitwise the baseline's", gb_batch_isa_str(isa));
	}
	free(out);
}

static void check_invalid(void)
{
	gb_model m;
	double x0[1][3] = { { 1, 3, 0 } }, out[3];
	gb_batch_opts o = { 1e-8, 1e-10, GB_BATCH_AUTO };
	gb_error err;

	gb_model_init_paper(&m);
	GB_CHECK(gb_batch_section_run(&m, (const double (*)[3])x0, 0, 0, 1, &o, out, NULL,
				      &err) == GB_EINVAL, "no lanes");
	o.rtol = 0;
	GB_CHECK(gb_batch_section_run(&m, (const double (*)[3])x0, 1, 0, 1, &o, out, NULL,
				      &err) == GB_EINVAL, "rtol 0");
	o.rtol = 1e-8;
	m.eta = -1;
	GB_CHECK(gb_batch_section_run(&m, (const double (*)[3])x0, 1, 0, 1, &o, out, NULL,
				      &err) == GB_EINVAL, "bad model");
	gb_model_init_paper(&m);
	GB_CHECK(gb_batch_section_run(&m, (const double (*)[3])x0, 1, 0, 1, &o, out, NULL,
				      &err) == GB_OK && memcmp(out, x0[0], sizeof out) == 0,
		 "one point, no transient: the start");
}

int main(void)
{
	check_sincos();
	check_lanes();
	check_invalid();
	return gb_test_done();
}
