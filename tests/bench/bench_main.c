/* bench_main.c: dispatch `gimbal bench NAME`. */
#include <stdio.h>
#include <string.h>

#include "tests/bench/bench.h"

int gb_bench_main(int argc, char **argv)
{
	if (argc < 1 || strcmp(argv[0], "--help") == 0 || strcmp(argv[0], "help") == 0) {
		fputs("usage: gimbal bench integrators|analyses|ihb|lu|batch|http|basins|control|mpi "
		      "[--json] [--quick]\n"
		      "  integrators  work-precision of every method on three cases, and the raw\n"
		      "               cost of an RHS evaluation against a bare loop, and the\n"
		      "               batched dop853's time per trajectory beside the scalar's,\n"
		      "               and the batched Lyapunov run's beside gb_lyapunov_run's\n"
		      "  analyses     the paper-size bifurcation diagram (two branches; fixed mode\n"
		      "               batched against scalar) and one Lyapunov spectrum to 1e-3,\n"
		      "               with their errors (--lyapunov: the spectrum alone)\n"
		      "  ihb          harmonic balance: N against error, steps and time for a 1T\n"
		      "               and a 2T orbit, beside shooting's time at 1e-10 (--gaps:\n"
		      "               the longest time between two cancel checks of ihb jobs)\n"
		      "  lu           the blocked LU with checks (ihb's solves) against the\n"
		      "               one-call LAPACK LU at ihb's sizes, --big also at N = 2048\n"
		      "  batch        the batched dop853 (SIMD lanes of trajectories) against the\n"
		      "               scalar one on 64 sections of gamma 2.9 .. 3.0, and the\n"
		      "               batched Lyapunov run against gb_lyapunov_run on 16 values\n"
		      "               (--lyapunov: that part alone; --images: the basin kind's\n"
		      "               node images and settling rounds alone, counted)\n"
		      "  http         the daemon under 100 keep-alive connections: req/s and\n"
		      "               p50/p99 of a stored result, a cached POST and /healthz\n"
		      "  basins       cells per second of basin maps (MICM, lazy, direct) on\n"
		      "               section scenes and a 3-D grid, 1 and 2 workers (--quick,\n"
		      "               --big; --full: the 303^3 grid and the 303^2 scene)\n"
		      "  control      a Lyapunov sweep of 100 constant torques (chaos at gamma\n"
		      "               2.822 and where the torque ends it), exponents to 1e-3;\n"
		      "               the control kind's scan rows batched against scalar\n"
		      "               (--rows: that part alone)\n"

		      "  mpi          gimbal run --mpi: the master's dispatch rate (empty units,\n"
		      "               2..16 oversubscribed ranks) and the parallel efficiency at\n"
		      "               N = 2 beside threads (a Lyapunov sweep, a basin grid),\n"
		      "               with the CPU time of each run\n", stdout);
		return argc < 1 ? 2 : 0;
	}
	if (strcmp(argv[0], "integrators") == 0)
		return gb_bench_integrators(argc - 1, argv + 1);
	if (strcmp(argv[0], "ihb") == 0)
		return gb_bench_ihb(argc - 1, argv + 1);
	if (strcmp(argv[0], "lu") == 0)
		return gb_bench_lu(argc - 1, argv + 1);
	if (strcmp(argv[0], "batch") == 0) {
		int only_lya = 0, rc = 0, a;

		for (a = 1; a < argc; a++) {
			only_lya |= strcmp(argv[a], "--lyapunov") == 0;
			if (strcmp(argv[a], "--images") == 0)
				return gb_bench_batch(argc - 1, argv + 1);
		}
		if (!only_lya)
			rc = gb_bench_batch(argc - 1, argv + 1);
		return rc != 0 ? rc : gb_bench_batch_lyapunov(argc - 1, argv + 1);
	}
	if (strcmp(argv[0], "http") == 0)
		return gb_bench_http(argc - 1, argv + 1);
	if (strcmp(argv[0], "basins") == 0)
		return gb_bench_basin(argc - 1, argv + 1);
	if (strcmp(argv[0], "control") == 0)
		return gb_bench_control(argc - 1, argv + 1);
	if (strcmp(argv[0], "mpi") == 0)
		return gb_bench_mpi(argc - 1, argv + 1);
	if (strcmp(argv[0], "analyses") == 0)
		return gb_bench_analyses(argc - 1, argv + 1);
	fprintf(stderr, "gimbal bench: unknown benchmark '%s'\n", argv[0]);
	return 2;
}
