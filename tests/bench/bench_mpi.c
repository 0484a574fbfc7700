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
 *               about 1 s on one core) at N = 1 and N = 2 ranks of one compute thread
 *               (--threads 1), wall time of the whole mpirun (start-up included) and
 *               with the start-up of an empty run at the same N subtracted; E = T1 /
 *               (2 T2). Beside it, one rank of N = 1 and 2 compute threads (mpirun
 *               --bind-to none -np 1 ... --threads N: bound, as mpirun binds a rank at
 *               -np 1, both threads would share one core), and `gimbal run --workers 1`
 *               and `--workers 2` (threads, one process), the same job. Median of 5
 *               (1 with --quick).
 *   basin       the same for a basin job on a 3-D grid (micm, 24 x 25 x 24 cells: node
 *               images in 15 slabs over the ranks, then the map on every rank and the
 *               settling rounds' tasks over the ranks, the check on rank 0; --quick:
 *               16 x 17 x 16, 5 slabs).
 *   cpu         beside every wall time the CPU time (user + sys) of the whole run, all
 *               ranks and mpirun (getrusage of the children): CPU at N = 2 over CPU at
 *               N = 1 is what the split costs, and does not depend on the machine's load
 *               as the wall times do.
 *
 * mpirun is run root-safe (--allow-run-as-root) with the container settings of SCALE.md
 * and the inherited OMPI_*, PMIX_*, PMI_* variables removed; a build without MPI, or no
 * mpirun on PATH, says so and exits 2. Timings on a shared machine are noisy: the medians
 * and the side-by-side ratios are the figures.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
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

/* A basin job on a 3-D grid: %d x %d x %d cells. */
static const char gb_bm_basin[] =
	"{\"kind\":\"basin\",\"model\":{\"gamma\":2.9},\"check_cells\":100,\"grid\":{"
	"\"x1\":{\"from\":-2,\"to\":2,\"count\":%d},\"beta\":{\"from\":-3.141592653589793,"
	"\"to\":3.141592653589793,\"count\":%d},\"beta_dot\":{\"from\":-3,\"to\":3,"
	"\"count\":%d}}}";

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

/* CPU time (user + sys) of the waited-for children so far. */
static double gb_bm_child_cpu(void)
{
	struct rusage ru;

	if (getrusage(RUSAGE_CHILDREN, &ru) != 0)
		return 0;
	return (double)ru.ru_utime.tv_sec + 1e-6 * (double)ru.ru_utime.tv_usec +
	       (double)ru.ru_stime.tv_sec + 1e-6 * (double)ru.ru_stime.tv_usec;
}

static double gb_bm_last_cpu;   /* CPU time of the last gb_bm_run */

/* Run cmd, its stdout's first line into line (may be NULL); the wall time, or -1
 * (gb_bm_last_cpu: its CPU time). */
static double gb_bm_run(const char *cmd, char *line, size_t size)
{
	double t0 = gb_bm_now(), t, c0 = gb_bm_child_cpu();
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
	if (pclose(f) != 0)
		return -1;
	gb_bm_last_cpu = gb_bm_child_cpu() - c0;
	return t;
}

/* Wall and CPU medians of one job at N = 1, 2 ranks and 1, 2 threads. */
typedef struct gb_bm_eff {
	double mpi[2], mpi_cpu[2];  /* mpirun -np N --threads 1 */
	double rth[2], rth_cpu[2];  /* mpirun -np 1 --bind-to none --threads N */
	double thr[2], thr_cpu[2];  /* gimbal run --workers N */
} gb_bm_eff;

static void gb_bm_eff_run(const char *self, const char *spec, int reps, gb_bm_eff *e)
{
	char cmd[8192];
	double v[5], c[5];
	int i, k;

	for (i = 0; i < 2; i++) {
		for (k = 0; k < reps; k++) {
			snprintf(cmd, sizeof cmd, GB_MPIRUN " -np %d '%s' run --mpi --no-cache "
				 "--threads 1 '%s' >/dev/null 2>&1", i + 1, self, spec);
			v[k] = gb_bm_run(cmd, NULL, 0);
			c[k] = gb_bm_last_cpu;
		}
		e->mpi[i] = gb_bm_median(v, reps);
		e->mpi_cpu[i] = gb_bm_median(c, reps);
		for (k = 0; k < reps; k++) {
			snprintf(cmd, sizeof cmd, GB_MPIRUN " --bind-to none -np 1 '%s' run --mpi "
				 "--no-cache --threads %d '%s' >/dev/null 2>&1", self, i + 1, spec);
			v[k] = gb_bm_run(cmd, NULL, 0);
			c[k] = gb_bm_last_cpu;
		}
		e->rth[i] = gb_bm_median(v, reps);
		e->rth_cpu[i] = gb_bm_median(c, reps);
		for (k = 0; k < reps; k++) {
			snprintf(cmd, sizeof cmd, "'%s' run --no-cache --workers %d '%s' >/dev/null "
				 "2>&1", self, i + 1, spec);
			v[k] = gb_bm_run(cmd, NULL, 0);
			c[k] = gb_bm_last_cpu;
		}
		e->thr[i] = gb_bm_median(v, reps);
		e->thr_cpu[i] = gb_bm_median(c, reps);
	}
}

/* A spec into a temporary file (its name in path); 0 or -1. */
static int gb_bm_spec_file(char *path, const char *text)
{
	int fd = mkstemp(path);
	FILE *f;

	if (fd < 0 || (f = fdopen(fd, "w")) == NULL)
		return -1;
	fputs(text, f);
	return fclose(f) == 0 ? 0 : -1;
}

static void gb_bm_eff_print(const char *what, const gb_bm_eff *e, const double *startup)
{
	printf("\nparallel efficiency at N = 2: %s\n", what);
	printf("  %-28s %9s %9s %7s %9s %9s %7s\n", "", "N = 1", "N = 2", "E", "CPU 1",
	       "CPU 2", "ratio");
	printf("  %-28s %8.2fs %8.2fs %7.3f %8.2fs %8.2fs %7.3f\n", "mpirun -np N (wall)",
	       e->mpi[0], e->mpi[1], e->mpi[0] / (2 * e->mpi[1]), e->mpi_cpu[0], e->mpi_cpu[1],
	       e->mpi_cpu[1] / e->mpi_cpu[0]);
	if (startup != NULL) {
		printf("  %-28s %8.2fs %8.2fs\n", "  start-up (empty run)", startup[0],
		       startup[1]);
		printf("  %-28s %8.2fs %8.2fs %7.3f\n", "  without start-up",
		       e->mpi[0] - startup[0], e->mpi[1] - startup[1],
		       (e->mpi[0] - startup[0]) / (2 * (e->mpi[1] - startup[1])));
	}
	printf("  %-28s %8.2fs %8.2fs %7.3f %8.2fs %8.2fs %7.3f\n", "mpirun -np 1 --threads N",
	       e->rth[0], e->rth[1], e->rth[0] / (2 * e->rth[1]), e->rth_cpu[0], e->rth_cpu[1],
	       e->rth_cpu[1] / e->rth_cpu[0]);
	printf("  %-28s %8.2fs %8.2fs %7.3f %8.2fs %8.2fs %7.3f\n", "gimbal run --workers N",
	       e->thr[0], e->thr[1], e->thr[0] / (2 * e->thr[1]), e->thr_cpu[0], e->thr_cpu[1],
	       e->thr_cpu[1] / e->thr_cpu[0]);
}

static void gb_bm_eff_json(const char *name, const gb_bm_eff *e)
{
	printf(",\"%s\":{\"mpi_s\":[%.3f,%.3f],\"mpi_cpu_s\":[%.3f,%.3f],\"rank_threads_s\":"
	       "[%.3f,%.3f],\"rank_threads_cpu_s\":[%.3f,%.3f],\"threads_s\":"
	       "[%.3f,%.3f],\"threads_cpu_s\":[%.3f,%.3f],\"mpi_e2\":%.3f,"
	       "\"rank_threads_e2\":%.3f,\"threads_e2\":%.3f}",
	       name, e->mpi[0], e->mpi[1], e->mpi_cpu[0], e->mpi_cpu[1], e->rth[0], e->rth[1],
	       e->rth_cpu[0], e->rth_cpu[1], e->thr[0], e->thr[1], e->thr_cpu[0], e->thr_cpu[1],
	       e->mpi[0] / (2 * e->mpi[1]), e->rth[0] / (2 * e->rth[1]),
	       e->thr[0] / (2 * e->thr[1]));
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
	char basinpath[] = "/tmp/gimbal-bench-mpi-basin-XXXXXX", basin[1024];
	int json = 0, quick = 0, reps, a, i, k, bn;
	double rate[4], t_empty[2], v[5];
	gb_bm_eff lya, bsn;
	ssize_t n;

	for (a = 0; a < argc; a++) {
		json |= strcmp(argv[a], "--json") == 0;
		quick |= strcmp(argv[a], "--quick") == 0;
	}
	reps = quick ? 1 : 5;
	bn = quick ? 16 : 24;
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
	if (gb_bm_spec_file(specpath, gb_bm_spec) != 0)
		return 2;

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
	gb_bm_eff_run(self, specpath, reps, &lya);
	for (i = 0; i < 2; i++) {
		for (k = 0; k < reps; k++) {
			snprintf(cmd, sizeof cmd, GB_MPIRUN " -np %d '%s' run --mpi --empty-units 1 "
				 ">/dev/null 2>&1", i + 1, self);
			v[k] = gb_bm_run(cmd, NULL, 0);
		}
		t_empty[i] = gb_bm_median(v, reps);
	}
	snprintf(basin, sizeof basin, gb_bm_basin, bn, bn + 1, bn);
	if (gb_bm_spec_file(basinpath, basin) != 0)
		return 2;
	gb_bm_eff_run(self, basinpath, reps, &bsn);
	unlink(specpath);
	unlink(basinpath);
	if (json) {
		printf("{\"reps\":%d,\"dispatch\":[", reps);
		for (i = 0; i < 4; i++)
			printf("%s{\"ranks\":%d,\"units_per_second\":%.0f}", i ? "," : "", ranks[i],
			       rate[i]);
		printf("],\"startup_s\":[%.3f,%.3f]", t_empty[0], t_empty[1]);
		gb_bm_eff_json("lyapunov", &lya);
		gb_bm_eff_json("basin", &bsn);
		printf("}\n");
		return 0;
	}
	printf("gimbal run --mpi on this machine (%ld cores online; medians of %d)\n",
	       sysconf(_SC_NPROCESSORS_ONLN), reps);
	printf("\nmaster's dispatch rate, empty units, oversubscribed ranks\n");
	printf("  %6s  %14s\n", "ranks", "units/s");
	for (i = 0; i < 4; i++)
		printf("  %6d  %14.0f\n", ranks[i], rate[i]);
	gb_bm_eff_print("Lyapunov sweep, 48 values (6 units)", &lya, t_empty);
	snprintf(basin, sizeof basin, "basin, micm, %d x %d x %d cells (%d slabs of node "
		 "images, then settling rounds over the ranks)", bn, bn + 1, bn, quick ? 5 : 15);
	gb_bm_eff_print(basin, &bsn, NULL);
	return 0;
}
