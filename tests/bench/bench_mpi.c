/*
 * bench_mpi.c: `gimbal bench mpi [--json] [--quick]`: a simulated scale figure for
 * `gimbal run --mpi` (server/mpirun.c) on this machine.
 *
 *   dispatch    the master's dispatch rate: K empty units (`run --mpi --empty-units K`:
 *               no job, every unit's output empty) over N = 2, 4, 8, 16 ranks, all on
 *               this machine's cores (--oversubscribe): units per second as rank 0
 *               measures it from the first hand-out to the last answer (mpirun's
 *               start-up excluded). Median of 3 runs (1 with --quick).
 *   efficiency  a Lyapunov sweep (fixed mode, 48 values: 6 units of 8 values, each
 *               about 1 s on one core) at N = 1 and N = 2 ranks, wall time of the whole
 *               mpirun (start-up included) and with the start-up of an empty run at the
 *               same N subtracted; E = T1 / (2 T2). Beside it, `gimbal run --workers 1`
 *               and `--workers 2` (threads, one process), the same job. Median of 3
 *               (1 with --quick).
 *
 * mpirun is run root-safe (--allow-run-as-root) with the container settings of SCALE.md
 * and the inherited OMPI_*, PMIX_*, PMI_* variables removed; a build without MPI, or no
 * mpirun on PATH, says so and exits 2. Timings on a shared machine are noisy: the medians
 * and the side-by-side ratios are the figures.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "tests/bench/bench.h"

extern char **environ;

#define GB_MPIRUN "mpirun --allow-run-as-root --oversubscribe --mca btl self,vader " \
		  "--mca btl_vader_single_copy_mechanism none"

static const char gb_bm_spec[] =
	"{\"kind\":\"lyapunov\",\"model\":{\"gamma\":2.6},\"periods\":1600,"
	"\"sweep\":{\"parameter\":\"gamma\",\"from\":2.6,\"to\":2.9,\"count\":48,"
	"\"mode\":\"fixed\"}}";

static double gb_bm_now(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int gb_bm_cmp(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return (x > y) - (x < y);
}

static double gb_bm_median(double *v, int n)
{
	qsort(v, (size_t)n, sizeof *v, gb_bm_cmp);
	return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* Remove OMPI_*, PMIX_*, PMI_* from the environment (a nested mpirun must not see them). */
static void gb_bm_strip_env(void)
{
	int again = 1;

	while (again) {
		char **e;

		again = 0;
		for (e = environ; *e != NULL; e++) {
			if (strncmp(*e, "OMPI_", 5) == 0 || strncmp(*e, "PMIX_", 5) == 0 ||
			    strncmp(*e, "PMI_", 4) == 0) {
				char name[256];
				size_t n = strcspn(*e, "=");

				if (n >= sizeof name)
					n = sizeof name - 1;
				memcpy(name, *e, n);
				name[n] = '\0';
				unsetenv(name);
				again = 1;
				break;
			}
		}
	}
}

/* Run cmd, its stdout's first line into line (may be NULL); the wall time, or -1. */
static double gb_bm_run(const char *cmd, char *line, size_t size)
{
	double t0 = gb_bm_now(), t;
	FILE *f = popen(cmd, "r");
	char buf[4096];
	int first = 1;

	if (f == NULL)
		return -1;
	while (fgets(buf, sizeof buf, f) != NULL) {
		if (first && line != NULL) {
			size_t m = strlen(buf) < size - 1 ? strlen(buf) : size - 1;

			memcpy(line, buf, m);
			line[m] = '\0';
		}
		first = 0;
	}
	t = gb_bm_now() - t0;
	return pclose(f) == 0 ? t : -1;
}

/* units_per_second of an empty run's line, or -1. */
static double gb_bm_rate(const char *line)
{
	const char *p = strstr(line, "\"units_per_second\":");

	return p != NULL ? strtod(p + 19, NULL) : -1;
}

int gb_bench_mpi(int argc, char **argv)
{
	static const int ranks[] = { 2, 4, 8, 16 };
	char self[4096], cmd[8192], line[512], specpath[] = "/tmp/gimbal-bench-mpi-XXXXXX";
	int json = 0, quick = 0, reps, a, i, k, fd;
	double rate[4], t_mpi[2], t_empty[2], t_thr[2], v[3];
	ssize_t n;
	FILE *f;

	for (a = 0; a < argc; a++) {
		json |= strcmp(argv[a], "--json") == 0;
		quick |= strcmp(argv[a], "--quick") == 0;
	}
	reps = quick ? 1 : 3;
	n = readlink("/proc/self/exe", self, sizeof self - 1);
	if (n <= 0)
		return 2;
	self[n] = '\0';
	snprintf(cmd, sizeof cmd, "'%s' run --mpi --help >/dev/null 2>&1", self);
	if (system(cmd) != 0 || system("command -v mpirun >/dev/null 2>&1") != 0) {
		fprintf(stderr, "gimbal bench mpi: needs a gimbal built with MPI and mpirun on "
			"PATH (deploy/install-deps.sh installs Open MPI)\n");
		return 2;
	}
	gb_bm_strip_env();
	fd = mkstemp(specpath);
	if (fd < 0 || (f = fdopen(fd, "w")) == NULL)
		return 2;
	fputs(gb_bm_spec, f);
	fclose(f);

	/* dispatch rate */
	for (i = 0; i < 4; i++) {
		for (k = 0; k < reps; k++) {
			snprintf(cmd, sizeof cmd, GB_MPIRUN " -np %d '%s' run --mpi --empty-units "
				 "%d 2>/dev/null", ranks[i], self, quick ? 5000 : 20000);
			v[k] = gb_bm_run(cmd, line, sizeof line) < 0 ? -1 : gb_bm_rate(line);
		}
		rate[i] = gb_bm_median(v, reps);
	}
	/* efficiency at N = 2 */
	for (i = 0; i < 2; i++) {
		for (k = 0; k < reps; k++) {
			snprintf(cmd, sizeof cmd, GB_MPIRUN " -np %d '%s' run --mpi --no-cache '%s' "
				 ">/dev/null 2>&1", i + 1, self, specpath);
			v[k] = gb_bm_run(cmd, NULL, 0);
		}
		t_mpi[i] = gb_bm_median(v, reps);
		for (k = 0; k < reps; k++) {
			snprintf(cmd, sizeof cmd, GB_MPIRUN " -np %d '%s' run --mpi --empty-units 1 "
				 ">/dev/null 2>&1", i + 1, self);
			v[k] = gb_bm_run(cmd, NULL, 0);
		}
		t_empty[i] = gb_bm_median(v, reps);
		for (k = 0; k < reps; k++) {
			snprintf(cmd, sizeof cmd, "'%s' run --no-cache --workers %d '%s' >/dev/null "
				 "2>&1", self, i + 1, specpath);
			v[k] = gb_bm_run(cmd, NULL, 0);
		}
		t_thr[i] = gb_bm_median(v, reps);
	}
	unlink(specpath);
	if (json) {
		printf("{\"dispatch\":[");
		for (i = 0; i < 4; i++)
			printf("%s{\"ranks\":%d,\"units_per_second\":%.0f}", i ? "," : "", ranks[i],
			       rate[i]);
		printf("],\"efficiency\":{\"mpi_s\":[%.3f,%.3f],\"startup_s\":[%.3f,%.3f],"
		       "\"threads_s\":[%.3f,%.3f],\"mpi_e2\":%.3f,\"mpi_e2_net\":%.3f,"
		       "\"threads_e2\":%.3f}}\n", t_mpi[0], t_mpi[1], t_empty[0], t_empty[1],
		       t_thr[0], t_thr[1], t_mpi[0] / (2 * t_mpi[1]),
		       (t_mpi[0] - t_empty[0]) / (2 * (t_mpi[1] - t_empty[1])),
		       t_thr[0] / (2 * t_thr[1]));
		return 0;
	}
	printf("gimbal run --mpi on this machine (%ld cores online; medians of %d)\n",
	       sysconf(_SC_NPROCESSORS_ONLN), reps);
	printf("\nmaster's dispatch rate, empty units, oversubscribed ranks\n");
	printf("  %6s  %14s\n", "ranks", "units/s");
	for (i = 0; i < 4; i++)
		printf("  %6d  %14.0f\n", ranks[i], rate[i]);
	printf("\nparallel efficiency at N = 2: Lyapunov sweep, 48 values (6 units)\n");
	printf("  %-28s %9s %9s %7s\n", "", "N = 1", "N = 2", "E");
	printf("  %-28s %8.2fs %8.2fs %7.3f\n", "mpirun -np N (wall)", t_mpi[0], t_mpi[1],
	       t_mpi[0] / (2 * t_mpi[1]));
	printf("  %-28s %8.2fs %8.2fs\n", "  start-up (empty run)", t_empty[0], t_empty[1]);
	printf("  %-28s %8.2fs %8.2fs %7.3f\n", "  without start-up", t_mpi[0] - t_empty[0],
	       t_mpi[1] - t_empty[1],
	       (t_mpi[0] - t_empty[0]) / (2 * (t_mpi[1] - t_empty[1])));
	printf("  %-28s %8.2fs %8.2fs %7.3f\n", "gimbal run --workers N", t_thr[0], t_thr[1],
	       t_thr[0] / (2 * t_thr[1]));
	return 0;
}
