/*
 * test_batch.c: the batched dop853 (core/batch.h) against the scalar one, and its
 * vector sin/cos against libm:
 *   - gb_batch_sincos within 2 ulp of libm's sin and cos (the measured maximum is
 *     printed; the reference is libm, itself within 1 ulp of the true value) on
 *     200000 points log-uniform in 1e-300 .. 1e5 of both signs, uniform in -2300 .. 2300
 *     (the range of beta and eta tau in 364 periods), the doubles next to k pi / 2 for
 *     k up to 60000, and exact libm results beyond 1e5 (the fallback); zero, huge and
 *     non-finite arguments;
 *   - gb_batch_pow (the controller's err^expo1 and facold^beta) against libm's pow;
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
 *   - the per-lane counters (gb_batch_lane) against gb_ode's for the same run: a lone
 *     lane at gamma 2.9, 100 + 16 periods at rtol 1e-10, counts as gb_ode does (RHS
 *     evaluations exactly 2 + 12 per trial step) and takes about the scalar run's steps:
 *     not exactly, since near-threshold accept decisions differ after ulp-different
 *     sines and a vector pow (measured: 42442 + 3234 against 42435 + 3250), so accepted steps and RHS
 *     evaluations within 0.5%, rejected within 2%, the local error sum within 1%; the
 *     lanes sum to the run's totals;
 *   - a lane's numbers do not depend on the lanes beside it: 7 lanes (chaotic, periodic,
 *     rotating, and one near the equilibrium whose steps grow past |eta h| = 1/8, where
 *     sin(eta tau) switches from angle addition to a direct sincos), run together and
 *     each alone, bitwise equal on every path (a group-wide switch would tie a lane to
 *     its group-mates and to the vector width);
 *   - progress and cancel: fractions in [0, 1] and non-decreasing; a callback that
 *     never stops leaves the section points bitwise those of a run without one; one
 *     that stops gives GB_ECANCELED within 100 ms of the request (wall clock, a bound
 *     for a loaded machine: the poll is every 64 vector steps, a few hundred us);
 *   - invalid input: a bad model, no lanes, a bad tolerance.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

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

/*
 * The controller's vector pow (gb_batch_pow: e^(y log x)) against libm's pow, at the
 * two exponents the controller uses (1/8 - 0.75 0.04 on err, 0.04 on facold), on
 * 100000 points log-uniform over [1e-300, 1e300] (err is clamped there) and 100000 in
 * [1e-4, 1] (facold's range, and err of the accepted steps). The rounding of log x
 * (half an ulp of |log x| <= 691) times y is an error of e^(y log x) relative to it of
 * about |y log x| 2^-53, so the bound is 2 + 2 |y log x| ulp (measured: 105 ulp at
 * most over the whole range, where |y log x| reaches 66; 2 ulp on [1e-4, 1]; printed):
 * a relative 1.2e-14 at worst on a step size. Every path bitwise the baseline's.
 */
static void check_pow(void)
{
	enum { N = 200000 };
	const double ys[2] = { 1.0 / 8 - 0.75 * 0.04, 0.04 };
	double *x = malloc(3 * N * sizeof *x), *p = x + N, *p2 = x + 2 * N, emax = 0, eslack = 0;
	double enear = 0;
	unsigned long long st = 777;
	gb_batch_isa isa;
	size_t i;
	int k;

	GB_CHECK(x != NULL, "memory");
	if (x == NULL)
		return;
	for (i = 0; i < N; i++)
		x[i] = i < N / 2 ? pow(10.0, -300 + 600 * rnd(&st)) : pow(10.0, -4 * rnd(&st));
	for (k = 0; k < 2; k++) {
		GB_CHECK(gb_batch_pow(x, N, ys[k], GB_BATCH_BASELINE, p) == GB_OK, "baseline pow");
		for (i = 0; i < N; i++) {
			double e = ulp_err(p[i], pow(x[i], ys[k]));
			double bound = 2 + 2 * fabs(ys[k] * log(x[i]));

			emax = fmax(emax, e);
			if (i >= N / 2)
				enear = fmax(enear, e);
			eslack = fmax(eslack, e / bound);
		}
		for (isa = GB_BATCH_AVX2; isa <= GB_BATCH_AVX512; isa++) {
			if (!gb_batch_isa_supported(isa))
				continue;
			GB_CHECK(gb_batch_pow(x, N, ys[k], isa, p2) == GB_OK, "%s pow",
				 gb_batch_isa_str(isa));
			GB_CHECK(memcmp(p, p2, N * sizeof *p) == 0, "%s pow bitwise the baseline's",
				 gb_batch_isa_str(isa));
		}
	}
	printf("pow: max error against libm %.3f ulp (%.3f on [1e-4, 1]), at most %.3f of the "
	       "bound 2 + 2 |y log x| ulp\n", emax, enear, eslack);
	GB_CHECK(eslack <= 1.0, "pow within 2 + 2 |y log x| ulp of libm (%.3f of it)", eslack);
	free(x);
}

static double now_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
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
	gb_batch_opts o = { .rtol = 1e-10, .atol = 1e-12, .isa = GB_BATCH_BASELINE };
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
	gb_batch_opts o = { .rtol = 1e-8, .atol = 1e-10, .isa = GB_BATCH_AUTO };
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

static void check_counts(void)
{
	gb_model m[5];
	double x0[5][3], out[5 * 3 * 16];
	gb_batch_lane ln[5];
	gb_batch_opts o = { .rtol = 1e-10, .atol = 1e-12, .lanes = ln };
	gb_batch_stats st;
	gb_section_spec s;
	gb_section_result r;
	unsigned long acc = 0, rej = 0, nfe = 0;
	double es = 0;
	int l;

	for (l = 0; l < 5; l++) {
		gb_model_init_paper(&m[l]);
		m[l].gamma = 2.9 - 0.05 * l;
		x0[l][0] = 1;
		x0[l][1] = 3;
		x0[l][2] = 0;
	}
	memset(&s, 0, sizeof s);
	s.model = m[0];
	memcpy(s.initial, x0[0], sizeof s.initial);
	s.transient_periods = 100;
	s.sample_periods = 16;
	s.method = &gb_stepper_dop853;
	s.ode.rtol = o.rtol;
	s.ode.atol = o.atol;
	GB_CHECK(gb_section_run(&s, NULL, NULL, &r, NULL) == GB_OK, "scalar run");
	GB_CHECK(gb_batch_section_run(m, (const double (*)[3])x0, 1, 100, 16, &o, out, &st,
				      NULL) == GB_OK, "one lane");
	printf("counts: lane %lu + %lu steps, %lu RHS, error sum %.6g; scalar %lu + %lu, %lu, "
	       "%.6g\n", ln[0].accepted, ln[0].rejected, ln[0].nfe, ln[0].err_sum,
	       r.stats.accepted, r.stats.rejected, r.stats.nfe, r.stats.err_sum);
	GB_CHECK_REL((double)ln[0].accepted, (double)r.stats.accepted, 5e-3,
		     "lone lane: the scalar run's accepted steps within 0.5%%");
	GB_CHECK_REL((double)ln[0].rejected, (double)r.stats.rejected, 2e-2,
		     "lone lane: the scalar run's rejected steps within 2%%");
	GB_CHECK_REL((double)ln[0].nfe, (double)r.stats.nfe, 5e-3,
		     "lone lane: the scalar run's RHS count within 0.5%%");
	GB_CHECK(ln[0].nfe == 2 + 12 * (ln[0].accepted + ln[0].rejected), "2 + 12 per step");
	GB_CHECK_REL(ln[0].err_sum, r.stats.err_sum, 1e-2, "lone lane: local error sum");
	GB_CHECK(st.nfe == ln[0].nfe && st.accepted == ln[0].accepted, "stats = the lane");
	gb_section_result_clear(&r);
	GB_CHECK(gb_batch_section_run(m, (const double (*)[3])x0, 5, 100, 16, &o, out, &st,
				      NULL) == GB_OK, "five lanes");
	for (l = 0; l < 5; l++) {
		acc += ln[l].accepted;
		rej += ln[l].rejected;
		nfe += ln[l].nfe;
		es += ln[l].err_sum;
		GB_CHECK(ln[l].nfe == 2 + 12 * (ln[l].accepted + ln[l].rejected) &&
			 ln[l].accepted > 0, "lane %d: 2 + 12 per step", l);
	}
	GB_CHECK(acc == st.accepted && rej == st.rejected && nfe == st.nfe,
		 "lanes sum to the totals");
	GB_CHECK_REL(es, st.err_sum, 1e-12, "lanes' error sums add up");
}

static void check_independent(void)
{
	enum { NI = 7, TRI = 50, NSI = 16 };
	const double gam[NI] = { 2.6, 0.05, 2.7, 2.9, 2.55, 3.0, 2.8 };
	gb_model m[NI];
	double x0[NI][3], all[NI * NSI * 3], one[NSI * 3], alt[NI * NSI * 3];
	gb_batch_lane ln[NI];
	gb_batch_opts o = { .rtol = 1e-6, .atol = 1e-8, .isa = GB_BATCH_BASELINE, .lanes = ln };
	gb_batch_isa isa;
	int l, same = 1;

	for (l = 0; l < NI; l++) {
		gb_model_init_paper(&m[l]);
		m[l].gamma = gam[l];
		x0[l][0] = 1;
		x0[l][1] = 3;
		x0[l][2] = 0;
	}
	GB_CHECK(gb_batch_section_run(m, (const double (*)[3])x0, NI, TRI, NSI, &o, all, NULL,
				      NULL) == GB_OK, "7 lanes");
	/* the lane near the equilibrium: its mean step is above 1 / (8 eta) */
	printf("independent: gamma 0.05 lane, %lu steps over %d periods (mean h %.3f, 1/(8 eta) "
	       "%.3f)\n", ln[1].accepted, TRI + NSI - 1, (TRI + NSI - 1) *
	       gb_model_period(&m[1]) / (double)ln[1].accepted, 0.125 / m[1].eta);
	GB_CHECK((double)ln[1].accepted * 0.125 / m[1].eta <
		 (TRI + NSI - 1) * gb_model_period(&m[1]), "a lane steps past |eta h| = 1/8");
	o.lanes = NULL;
	for (l = 0; l < NI; l++) {
		GB_CHECK(gb_batch_section_run(&m[l], (const double (*)[3])&x0[l], 1, TRI, NSI, &o,
					      one, NULL, NULL) == GB_OK, "lane %d alone", l);
		same &= memcmp(one, all + l * NSI * 3, sizeof one) == 0;
	}
	GB_CHECK(same, "every lane alone is bitwise the lane in the group");
	for (isa = GB_BATCH_AVX2; isa <= GB_BATCH_AVX512; isa++) {
		if (!gb_batch_isa_supported(isa))
			continue;
		o.isa = isa;
		GB_CHECK(gb_batch_section_run(m, (const double (*)[3])x0, NI, TRI, NSI, &o, alt,
					      NULL, NULL) == GB_OK &&
			 memcmp(alt, all, sizeof all) == 0, "%s: bitwise the baseline's",
			 gb_batch_isa_str(isa));
	}
}

typedef struct prog_rec {
	int calls, stop_at, bad;   /* calls so far; stop on call stop_at (0: never) */
	double last, t_stop;       /* last fraction; wall time of the stop request */
} prog_rec;

static int prog_cb(double f, void *ctx)
{
	prog_rec *pr = ctx;

	if (!(f >= pr->last && f <= 1.0))
		pr->bad++;
	pr->last = f;
	if (++pr->calls == pr->stop_at) {
		pr->t_stop = now_s();
		return 1;
	}
	return 0;
}

static void check_cancel(void)
{
	enum { NLC = 16, TRC = 200, NSC = 32 };
	gb_model m[NLC];
	double x0[NLC][3], *a = malloc(2 * NLC * NSC * 3 * sizeof *a), *b = a + NLC * NSC * 3;
	gb_batch_opts o = { .rtol = 1e-10, .atol = 1e-12 };
	prog_rec pr = { 0, 0, 0, 0, 0 };
	gb_error err;
	double t_end;
	int l;

	GB_CHECK(a != NULL, "memory");
	if (a == NULL)
		return;
	for (l = 0; l < NLC; l++) {
		gb_model_init_paper(&m[l]);
		m[l].gamma = 2.5 + 0.04 * l;
		x0[l][0] = 1;
		x0[l][1] = 3;
		x0[l][2] = 0;
	}
	GB_CHECK(gb_batch_section_run(m, (const double (*)[3])x0, NLC, TRC, NSC, &o, a, NULL,
				      NULL) == GB_OK, "no callback");
	o.progress = prog_cb;
	o.progress_ctx = &pr;
	GB_CHECK(gb_batch_section_run(m, (const double (*)[3])x0, NLC, TRC, NSC, &o, b, NULL,
				      NULL) == GB_OK, "a callback that never stops");
	printf("progress: %d calls, last fraction %.4f\n", pr.calls, pr.last);
	GB_CHECK(pr.calls >= 2 && pr.bad == 0, "fractions in [0, 1], non-decreasing (%d calls, "
		 "%d bad)", pr.calls, pr.bad);
	GB_CHECK(memcmp(a, b, NLC * NSC * 3 * sizeof *a) == 0,
		 "the callback does not change the results");
	memset(&pr, 0, sizeof pr);
	pr.stop_at = 2;
	GB_CHECK(gb_batch_section_run(m, (const double (*)[3])x0, NLC, TRC, NSC, &o, b, NULL,
				      &err) == GB_ECANCELED, "cancel: GB_ECANCELED");
	t_end = now_s();
	printf("cancel: returned %.3f ms after the request\n", 1e3 * (t_end - pr.t_stop));
	GB_CHECK(pr.calls == 2 && t_end - pr.t_stop < 0.1, "cancel within 100 ms (%.3f s)",
		 t_end - pr.t_stop);
	free(a);
}

int main(void)
{
	check_sincos();
	check_pow();
	check_lanes();
	check_counts();
	check_independent();
	check_cancel();
	check_invalid();
	return gb_test_done();
}
