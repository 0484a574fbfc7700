/*
 * bench_batch.c: `gimbal bench batch [--quick]`, the batched dop853 (core/batch.h)
 * against the scalar one on the bifurcation diagram's per-value work.
 *
 * Workload: L = 64 trajectories (16 with --quick), gamma evenly spaced over 2.9 .. 3.0,
 * the paper's other parameters, from (1, 3, 0), 300 transient + 64 sampled periods:
 * the section points of each. The scalar stepper is gb_section_run with dop853, one
 * trajectory after another; the batched one is gb_batch_section_run on every path the
 * CPU supports. Both at rtol 1e-8 and 1e-10 (atol rtol / 100), with the same controller,
 * so equal tolerance is equal error: the error printed (max over the lanes and points of
 * |x - x_ref|, x_ref the scalar run at rtol 1e-13) confirms it. Times are the minimum
 * of 5 runs of the whole set (the machine is shared: the minimum is the run least
 * disturbed by others), the stepper's runs interleaved, divided by L; the ratio is
 * scalar / batched per trajectory. --images: the basin kind's work alone (bench_images).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/batch.h"
#include "core/section.h"
#include "tests/bench/bench.h"

#define TR 300
#define NS 64

static double now(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* All L trajectories with the scalar stepper; seconds, or -1 on failure. */
static double run_scalar(const gb_model *m, const double (*x0)[3], size_t L, double rtol,
			 double *out, unsigned long *steps)
{
	double t0 = now();
	size_t l;

	*steps = 0;
	for (l = 0; l < L; l++) {
		gb_section_spec s;
		gb_section_result r;

		memset(&s, 0, sizeof s);
		s.model = m[l];
		memcpy(s.initial, x0[l], sizeof s.initial);
		s.transient_periods = TR;
		s.sample_periods = NS;
		s.method = &gb_stepper_dop853;
		s.ode.rtol = rtol;
		s.ode.atol = rtol * 1e-2;
		if (gb_section_run(&s, NULL, NULL, &r, NULL) != GB_OK)
			return -1;
		memcpy(out + 3 * NS * l, r.x, 3 * NS * sizeof *out);
		*steps += r.stats.accepted + r.stats.rejected;
		gb_section_result_clear(&r);
	}
	return now() - t0;
}

static double run_batch(const gb_model *m, const double (*x0)[3], size_t L, double rtol,
			gb_batch_isa isa, double *out, gb_batch_stats *st)
{
	gb_batch_opts o = { .rtol = rtol, .atol = rtol * 1e-2, .isa = isa };
	double t0 = now();

	if (gb_batch_section_run(m, x0, L, TR, NS, &o, out, st, NULL) != GB_OK)
		return -1;
	return now() - t0;
}

static double max_diff(const double *a, const double *b, size_t n)
{
	double d = 0;
	size_t i;

	for (i = 0; i < n; i++)
		d = fmax(d, fabs(a[i] - b[i]));
	return d;
}

static double cpu_thread(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/*
 * --images: the basin kind's batched work alone, counted. Node images: one period from
 * each node of a 41^3 grid (x1 in [-2, 2], beta in [-pi, pi], beta_dot in [-3, 3],
 * gamma 2.9) at rtol 1e-5, atol 1e-7 (GB_BASIN_IMAGE_RTOL, atol scaled as basin.c
 * does) in calls of 128 lanes; settling rounds: 2 periods from each node of 31^3 at
 * rtol 1e-8, atol 1e-10 in calls of 64 lanes (basin.c's sizes). Printed: thread CPU,
 * microseconds and RHS evaluations per lane-period, images per CPU-second, steps
 * (rejected) per period, the share of the vector slots that carried a lane's step
 * (accepted + rejected over group steps times the width) and CPU ns per lane-RHS.
 */
static int bench_images(void)
{
	int mode;

	for (mode = 0; mode < 2; mode++) {
		const int n = mode ? 31 : 41, R = mode ? 2 : 1;
		const size_t call = mode ? 64 : 128, N = (size_t)n * n * n;
		double (*x)[3] = malloc(N * sizeof *x), *out = malloc(3 * R * N * sizeof *out);
		gb_model *m = malloc(call * sizeof *m);
		gb_batch_opts o = { .rtol = mode ? 1e-8 : 1e-5, .atol = mode ? 1e-10 : 1e-7 };
		unsigned long acc = 0, rej = 0, gs = 0, nfe = 0;
		double c0, t, lp = (double)N * R;
		size_t i;
		int w = 0;

		if (x == NULL || out == NULL || m == NULL) {
			free(x);
			free(out);
			free(m);
			return 1;
		}
		for (i = 0; i < call; i++) {
			gb_model_init_paper(&m[i]);
			m[i].gamma = 2.9;
		}
		for (i = 0; i < N; i++) {
			x[i][0] = -2 + 4.0 * (double)(i / (n * n)) / (n - 1);
			x[i][1] = -M_PI + 2 * M_PI * (double)((i / n) % n) / (n - 1);
			x[i][2] = -3 + 6.0 * (double)(i % n) / (n - 1);
		}
		c0 = cpu_thread();
		for (i = 0; i < N; i += call) {
			size_t k = N - i < call ? N - i : call;
			gb_batch_stats st;

			if (gb_batch_section_run(m, (const double (*)[3])x + i, k, 1, R, &o,
						 out + 3 * R * i, &st, NULL) != GB_OK) {
				printf("%s: the batched run failed\n", mode ? "settle" : "images");
				break;
			}
			acc += st.accepted;
			rej += st.rejected;
			gs += st.group_steps;
			nfe += st.nfe;
			w = st.width;
		}
		t = cpu_thread() - c0;
		printf("%s %d^3 rtol %.0e, %zu-lane calls, width %d: cpu %.3f s, %.3f us and %.1f "
		       "RHS per lane-period, %.0f %s per cpu-s, steps per period %.1f (%.1f "
		       "rejected), slot use %.3f, %.2f ns per lane-RHS\n",
		       mode ? "settling" : "node images", n, o.rtol, call, w, t, 1e6 * t / lp,
		       (double)nfe / lp, lp / t, mode ? "lane-periods" : "images",
		       (double)(acc + rej) / lp, (double)rej / lp,
		       (double)(acc + rej) / ((double)gs * w), 1e9 * t / (double)nfe);
		free(x);
		free(out);
		free(m);
	}
	return 0;
}


int gb_bench_batch(int argc, char **argv)
{
	size_t L = 64, l, n;
	const double tols[2] = { 1e-8, 1e-10 };
	gb_model *m;
	double (*x0)[3], *ref, *out;
	unsigned long steps;
	int a, it, rep, rc = 1;

	for (a = 0; a < argc; a++) {
		if (strcmp(argv[a], "--quick") == 0)
			L = 16;
		if (strcmp(argv[a], "--images") == 0)
			return bench_images();
	}
	n = 3 * NS * L;
	m = malloc(L * sizeof *m);
	x0 = malloc(L * sizeof *x0);
	ref = malloc(2 * n * sizeof *ref);
	if (m == NULL || x0 == NULL || ref == NULL)
		goto done;
	out = ref + n;
	for (l = 0; l < L; l++) {
		gb_model_init_paper(&m[l]);
		m[l].gamma = 2.9 + 0.1 * (double)l / (double)(L - 1);
		x0[l][0] = 1;
		x0[l][1] = 3;
		x0[l][2] = 0;
	}
	printf("batch: %zu trajectories, gamma 2.9 .. 3.0, %d + %d periods, dop853 tableau\n",
	       L, TR, NS);
	if (run_scalar(m, (const double (*)[3])x0, L, 1e-13, ref, &steps) < 0)
		goto done;
	printf("%-9s %-8s %9s %11s %12s %10s %8s\n", "rtol", "stepper", "error", "steps/traj",
	       "ms/traj", "vs scalar", "idle");
	for (it = 0; it < 2; it++) {
		double wmin[4] = { INFINITY, INFINITY, INFINITY, INFINITY }, err[4] = { 0 };
		unsigned long lsteps[4] = { 0 }, gsteps[4] = { 0 };
		gb_batch_isa isa;

		for (rep = 0; rep < 5; rep++) {
			double w = run_scalar(m, (const double (*)[3])x0, L, tols[it], out, &steps);

			if (w < 0)
				goto done;
			wmin[0] = fmin(wmin[0], w);
			err[0] = max_diff(out, ref, n);
			lsteps[0] = steps;
			for (isa = GB_BATCH_BASELINE; isa <= GB_BATCH_AVX512; isa++) {
				gb_batch_stats st;

				if (!gb_batch_isa_supported(isa))
					continue;
				w = run_batch(m, (const double (*)[3])x0, L, tols[it], isa, out, &st);
				if (w < 0)
					goto done;
				wmin[isa] = fmin(wmin[isa], w);
				err[isa] = max_diff(out, ref, n);
				lsteps[isa] = st.accepted + st.rejected;
				gsteps[isa] = st.group_steps;
			}
		}
		printf("%-9.0e %-8s %9.2e %11.0f %12.3f %10s %8s\n", tols[it], "scalar", err[0],
		       (double)lsteps[0] / (double)L, 1e3 * wmin[0] / (double)L, "1.00", "-");
		for (isa = GB_BATCH_BASELINE; isa <= GB_BATCH_AVX512; isa++) {
			double width = isa == GB_BATCH_AVX512 ? 8 : 4;

			if (!gb_batch_isa_supported(isa))
				continue;
			/* idle: lane-steps spent waiting for the group's slowest lane */
			printf("%-9.0e %-8s %9.2e %11.0f %12.3f %9.2fx %7.1f%%\n", tols[it],
			       gb_batch_isa_str(isa), err[isa], (double)lsteps[isa] / (double)L,
			       1e3 * wmin[isa] / (double)L, wmin[0] / wmin[isa],
			       100.0 * (1.0 - (double)lsteps[isa] / ((double)gsteps[isa] * width)));
		}
	}
	rc = 0;
done:
	free(m);
	free(x0);
	free(ref);
	return rc;
}
