/*
 * bench_basin.c: `gimbal bench basins [--quick] [--big] [--full]`, cells per second of
 * the basin core (core/basin.h) at gamma 2.9 (the rotating pair R+, R-).
 *
 * Workloads: the section scene x1 = 0, beta over [-pi, pi] (periodic), beta_dot over
 * [-3, 3] at 101^2 (MICM, lazy MICM, direct) and 303^2 (MICM; direct too with --big),
 * and a 3-D grid x1 in [-2, 2], the same beta and beta_dot, 31^3 (MICM; 15^3 with
 * --quick). Each job runs its tasks on 1 worker and on 2 (pthreads over the image and
 * settle tasks, the phase-2 pass on the calling thread), and the labels of the two runs
 * are compared (they must be identical). Printed per run: wall time, cells per second,
 * node images (one period each: the floor of cell mapping is one period per node),
 * periods integrated in all (against that floor), cells settled by true integration,
 * the boundary share, and the CPU time split image / map / settle. The machine may be
 * shared: wall times are of single runs and move with the load; the process's CPU time
 * (all threads) and cells per CPU-second are what to read, and the 2-worker wall time
 * only when the machine is otherwise idle.
 *
 * --full: the targets, each one run on 2 workers: the paper's 303^3 MICM full
 * cell map (x1 in [-2, 2], beta over [-pi, pi], beta_dot over [-3, 3]; target <= 5 min on
 * 2 cores, memory < 2 GB) and the 303^2 section scene (x1 = 0, lazy MICM, the scene's
 * default; target <= 10 s). Printed: wall, CPU, cells per wall-s and per CPU-s, the
 * projected wall on 2 idle cores (CPU / 2), peak RSS (getrusage ru_maxrss, the process
 * so far), node images, periods per cell (floor 1), cells settled, and the share of the
 * CPU in the integrating phases (image tasks + settling; the phase-2 pass, which also
 * makes a scene's lazy images, counted apart).
 *
 * --settle N [--gamma G] [--check K]: one N^3 grid's settling in detail, and its labels
 * against true integration of K random cells (settle_study below).
 */
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

#include "core/basin.h"
#include "tests/bench/bench.h"

static double now(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* CPU time of the process (all threads): the measure that a loaded machine disturbs least. */
static double cpu(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Phase times of one job: wall, and CPU of the whole process. */
typedef struct times {
	double wall, cpu;               /* whole job */
	double img, map, settle;        /* CPU per phase */
} times;

typedef struct pool {
	gb_basin *b;
	int settle;             /* 0: image tasks, 1: settle tasks */
	size_t n;               /* tasks */
	atomic_size_t next;     /* next task to take */
	atomic_int failed;      /* a task failed */
} pool;

static void *worker(void *arg)
{
	pool *p = arg;
	size_t k;

	while ((k = atomic_fetch_add(&p->next, 1)) < p->n) {
		gb_status rc = p->settle ? gb_basin_settle_task(p->b, k, NULL, NULL, NULL)
					 : gb_basin_image_task(p->b, k, NULL, NULL, NULL);

		if (rc != GB_OK)
			atomic_store(&p->failed, 1);
	}
	return NULL;
}

/* Run n tasks of one kind on `workers` threads (the caller is one of them). */
static int run_tasks(gb_basin *b, int settle, size_t n, int workers)
{
	pthread_t th[8];
	pool p;
	int i;

	p.b = b;
	p.settle = settle;
	p.n = n;
	atomic_init(&p.next, 0);
	atomic_init(&p.failed, 0);
	for (i = 1; i < workers; i++)
		pthread_create(&th[i], NULL, worker, &p);
	worker(&p);
	for (i = 1; i < workers; i++)
		pthread_join(th[i], NULL);
	return atomic_load(&p.failed) ? -1 : 0;
}

static int run_job(const gb_basin_spec *s, int workers, gb_basin_result *res, times *tm)
{
	double t0 = now(), c0 = cpu(), c1, c2;
	gb_basin *b = gb_basin_new(s, NULL);
	size_t n;
	int rc = 0;

	if (b == NULL)
		return -1;
	rc = run_tasks(b, 0, gb_basin_image_tasks(b), workers);
	c1 = cpu();
	if (rc == 0 && gb_basin_map(b, NULL, NULL, NULL) != GB_OK)
		rc = -1;
	c2 = cpu();
	while (rc == 0 && (n = gb_basin_settle_tasks(b)) > 0) {
		rc = run_tasks(b, 1, n, workers);
		if (rc == 0 && gb_basin_settle_reduce(b, NULL, NULL, NULL) != GB_OK)
			rc = -1;
	}
	if (rc == 0 && gb_basin_result_get(b, res, NULL) != GB_OK)
		rc = -1;
	tm->wall = now() - t0;
	tm->cpu = cpu() - c0;
	tm->img = c1 - c0;
	tm->map = c2 - c1;
	tm->settle = tm->cpu - tm->img - tm->map;
	if (rc == 0)
		res->wall_s = tm->wall;
	gb_basin_free(b);
	return rc;
}

static void bench_one(const char *name, const gb_basin_spec *s)
{
	gb_basin_result r[2];
	times tm[2];
	int w, ok = 1;
	long c, diff = 0;

	for (w = 0; w < 2; w++)
		if (run_job(s, w + 1, &r[w], &tm[w]) != 0) {
			printf("%-22s failed\n", name);
			if (w == 1)
				gb_basin_result_clear(&r[0]);
			return;
		}
	for (c = 0; c < r[0].ncells; c++)
		diff += r[0].labels[c] != r[1].labels[c];
	ok = diff == 0 && r[0].nattr == r[1].nattr;
	for (w = 0; w < 2; w++) {
		const gb_basin_result *q = &r[w];
		const gb_basin_stats *t = &q->stats;
		int a;

		printf("%-20s %d %8ld %7.2f %7.2f %8.0f %8ld %8ld %5.2f %8ld %5.3f %5.1f/%4.1f/%5.1f  ",
		       name, w + 1, q->ncells, tm[w].wall, tm[w].cpu,
		       (double)q->ncells / tm[w].cpu, t->node_images, t->periods + t->node_images,
		       (double)(t->periods + t->node_images) / (double)q->ncells, t->settled,
		       q->boundary_share, tm[w].img, tm[w].map, tm[w].settle);
		for (a = 0; a < q->nattr; a++)
			printf("%s%+ld/%d %.3f", a ? ", " : "", q->attr[a].turns, q->attr[a].period,
			       q->attr[a].fraction);
		printf("%s\n", w == 1 ? (ok ? "  same labels" : "  LABELS DIFFER") : "");
	}
	gb_basin_result_clear(&r[0]);
	gb_basin_result_clear(&r[1]);
}

/* One run on 2 workers, with the --full figures. */
static void bench_full(const char *name, const gb_basin_spec *s)
{
	gb_basin_result r;
	struct rusage ru;
	times tm;
	int a;

	if (run_job(s, 2, &r, &tm) != 0) {
		printf("%s: failed\n", name);
		return;
	}
	getrusage(RUSAGE_SELF, &ru);
	printf("%s: %ld cells, wall %.1f s, cpu %.1f s (projected wall on 2 idle cores %.1f "
	       "s), %.0f cells/wall-s, %.0f cells/cpu-s, peak RSS %.0f MB\n", name, r.ncells,
	       tm.wall, tm.cpu, tm.cpu / 2, (double)r.ncells / tm.wall,
	       (double)r.ncells / tm.cpu, (double)ru.ru_maxrss / 1024);
	printf("  node images %ld (lazy %ld), periods %ld (%.2f a cell, floor 1), settled %ld "
	       "(%.3f of the cells), boundary share %.3f, image_rtol %.0e\n",
	       r.stats.node_images, r.stats.lazy_images, r.stats.periods + r.stats.node_images,
	       (double)(r.stats.periods + r.stats.node_images) / (double)r.ncells,
	       r.stats.settled, (double)r.stats.settled / (double)r.ncells, r.boundary_share,
	       s->image_rtol > 0 ? s->image_rtol : GB_BASIN_IMAGE_RTOL);
	printf("  cpu: images %.1f s, map pass %.1f s, settling %.1f s; integrating phases "
	       "%.1f %% of the cpu\n  attractors:", tm.img, tm.map, tm.settle,
	       100 * (tm.img + tm.settle) / tm.cpu);
	for (a = 0; a < r.nattr; a++)
		printf("%s %+ld/%d %.4f%s", a ? "," : "", r.attr[a].turns, r.attr[a].period,
		       r.attr[a].fraction, r.attr[a].verified ? "" : " (unverified)");
	printf("\n");
	fflush(stdout);         /* the 303^3 run takes minutes: show the scene's lines now */
	gb_basin_result_clear(&r);
}

/* Has cell c of the labels (shape n) a neighbour (3^3 - 1, beta wrapping when per) of
 * another label? */
static int on_boundary(const int16_t *lab, const long *n, int per, long c)
{
	long i0 = c / (n[1] * n[2]), i1 = (c / n[2]) % n[1], i2 = c % n[2];
	int d0, d1, d2;

	for (d0 = -1; d0 <= 1; d0++)
		for (d1 = -1; d1 <= 1; d1++)
			for (d2 = -1; d2 <= 1; d2++) {
				long j0 = i0 + d0, j1 = i1 + d1, j2 = i2 + d2;

				if (per && j1 < 0)
					j1 += n[1] - 1;
				else if (per && j1 > n[1] - 1)
					j1 -= n[1] - 1;
				if (j0 < 0 || j0 >= n[0] || j1 < 0 || j1 >= n[1] || j2 < 0 ||
				    j2 >= n[2])
					continue;
				if (lab[(j0 * n[1] + j1) * n[2] + j2] != lab[c])
					return 1;
			}
	return 0;
}

/*
 * --settle N [gamma G] [check K]: the settling of one N^3 MICM grid (x1 in [-2, 2], beta
 * over [-pi, pi], beta_dot over [-3, 3]) on 2 workers: the CPU of each phase, the cells
 * settled and how they were decided (near an attractor, next to fixed cells, by the node
 * image alone, by a period), the periods a trajectory took (histogram), the CPU a
 * settled period costs, then the labels of K random cells (a fixed LCG) against true
 * integration of the cell's state (gb_basin_classify_state: capture near the attractors'
 * points only, the map's labels unused) over all of them, the boundary cells (a
 * neighbour of another label) and the rest. The check's CPU is not in the phases'.
 */
static int settle_study(long n, double gamma, long check)
{
	gb_basin_spec s;
	gb_basin_result r;
	gb_basin *b;
	double c0 = cpu(), c1, c2, c3;
	uint64_t st = 0x9E3779B97F4A7C15ull;
	long k, agree = 0, nb = 0, nb_agree = 0, ni = 0, ni_agree = 0, unk = 0;
	size_t nt;
	int rc = 0, w;

	memset(&s, 0, sizeof s);
	gb_model_init_paper(&s.model);
	s.model.gamma = gamma;
	s.axis[0] = (gb_basin_axis){ -2, 2, n };
	s.axis[1] = (gb_basin_axis){ -M_PI, M_PI, n };
	s.axis[2] = (gb_basin_axis){ -3, 3, n };
	s.method = GB_BASIN_MICM;
	b = gb_basin_new(&s, NULL);
	if (b == NULL)
		return 1;
	rc = run_tasks(b, 0, gb_basin_image_tasks(b), 2);
	c1 = cpu();
	if (rc == 0 && gb_basin_map(b, NULL, NULL, NULL) != GB_OK)
		rc = -1;
	c2 = cpu();
	while (rc == 0 && (nt = gb_basin_settle_tasks(b)) > 0) {
		rc = run_tasks(b, 1, nt, 2);
		if (rc == 0 && gb_basin_settle_reduce(b, NULL, NULL, NULL) != GB_OK)
			rc = -1;
	}
	c3 = cpu();
	if (rc == 0 && gb_basin_result_get(b, &r, NULL) != GB_OK)
		rc = -1;
	if (rc != 0) {
		printf("settle study %ld^3 gamma %g: failed\n", n, gamma);
		gb_basin_free(b);
		return 1;
	}
	{
		const gb_basin_stats *t = &r.stats;
		long tr = t->by_attractor + t->by_basin + t->by_image + t->by_period;

		printf("settle study %ld^3 micm gamma %g (2 workers): cpu images %.2f s, map+groups "
		       "%.2f s, settle rounds %.2f s\n", n, gamma, c1 - c0, c2 - c1, c3 - c2);
		printf("  attractors %d, boundary share %.4f, settled %ld (%.4f of %ld), rounds %ld, "
		       "periods %ld (%.3f a settled cell), settle cpu %.2f us a period\n",
		       r.nattr, r.boundary_share, t->settled, (double)t->settled / (double)r.ncells,
		       r.ncells, t->settle_rounds, t->periods,
		       (double)t->periods / (double)t->settled,
		       1e6 * (c3 - c2) / (double)t->periods);
		printf("  decided (%ld trajectories): attractor %ld, fixed cells %ld, node image "
		       "%ld, period/max/failed %ld; periods 0..6,7+:", tr, t->by_attractor,
		       t->by_basin, t->by_image, t->by_period);
		for (w = 0; w < GB_BASIN_PHIST; w++)
			printf(" %ld", t->periods_hist[w]);
		printf("; relabelled %ld; groups %ld (dropped %ld), unknown %ld\n", t->relabelled,
		       t->groups, t->groups_dropped, r.unknown);
	}
	c0 = cpu();
	for (k = 0; k < check; k++) {
		double x[3];
		long c;
		int lab, bd;

		st = st * 6364136223846793005ull + 1442695040888963407ull;
		c = (long)((st >> 11) % (uint64_t)r.ncells);
		gb_basin_cell_state(b, c, x);
		if (gb_basin_classify_state(b, x, &lab, NULL) != GB_OK)
			continue;
		bd = on_boundary(r.labels, r.shape, r.beta_periodic, c);
		agree += lab == r.labels[c];
		unk += lab == GB_BASIN_UNKNOWN;
		nb += bd;
		nb_agree += bd && lab == r.labels[c];
		ni += !bd;
		ni_agree += !bd && lab == r.labels[c];
	}
	printf("  labels vs true integration of %ld random cells: all %ld (%.2f %%), boundary "
	       "%ld of %ld (%.2f %%), off the boundary %ld of %ld (%.2f %%); reference unknown "
	       "%ld; check cpu %.1f s\n", check, agree, 100.0 * (double)agree / (double)check,
	       nb_agree, nb, nb ? 100.0 * (double)nb_agree / (double)nb : 0, ni_agree, ni,
	       ni ? 100.0 * (double)ni_agree / (double)ni : 0, unk, cpu() - c0);
	fflush(stdout);
	gb_basin_result_clear(&r);
	gb_basin_free(b);
	return 0;
}

static void scene(gb_basin_spec *s, long n, gb_basin_method m, int lazy)
{
	memset(s, 0, sizeof *s);
	gb_model_init_paper(&s->model);
	s->model.gamma = 2.9;
	s->axis[0] = (gb_basin_axis){ 0, 0, 1 };
	s->axis[1] = (gb_basin_axis){ -M_PI, M_PI, n };
	s->axis[2] = (gb_basin_axis){ -3, 3, n };
	s->method = m;
	s->lazy = lazy;
}

int gb_bench_basin(int argc, char **argv)
{
	int quick = 0, big = 0, full = 0, i;
	long settle_n = 0, check = 2000;
	double gamma = 2.9;
	gb_basin_spec s;
	long n3;

	for (i = 0; i < argc; i++) {
		if (strcmp(argv[i], "--quick") == 0)
			quick = 1;
		else if (strcmp(argv[i], "--big") == 0)
			big = 1;
		else if (strcmp(argv[i], "--full") == 0)
			full = 1;
		else if (strcmp(argv[i], "--settle") == 0 && i + 1 < argc)
			settle_n = atol(argv[++i]);
		else if (strcmp(argv[i], "--gamma") == 0 && i + 1 < argc)
			gamma = atof(argv[++i]);
		else if (strcmp(argv[i], "--check") == 0 && i + 1 < argc)
			check = atol(argv[++i]);
	}
	if (settle_n > 1)
		return settle_study(settle_n, gamma, check);
	if (full) {
		printf("basins at gamma 2.9, rtol 1e-8, atol 1e-10, capture 1e-2, node images at "
		       "rtol %.0e; 2 workers\n", GB_BASIN_IMAGE_RTOL);
		fflush(stdout);
		scene(&s, 303, GB_BASIN_MICM, 1);
		bench_full("scene 303^2 lazy", &s);
		scene(&s, 303, GB_BASIN_MICM, 0);
		s.axis[0] = (gb_basin_axis){ -2, 2, 303 };
		bench_full("grid 303^3 micm", &s);
		return 0;
	}
	printf("basins at gamma 2.9, rtol 1e-8, atol 1e-10, capture 1e-2; periods = node images + "
	       "true integration; 'floor' = periods per cell\n");
	printf("%-20s %s %8s %7s %7s %8s %8s %8s %5s %8s %5s %s\n", "job", "w", "cells", "wall_s",
	       "cpu_s", "cells/cpu-s", "nodes", "periods", "floor", "settled", "bshare",
	       "cpu img/map/settle  attractors (turns/period fraction)");
	scene(&s, 101, GB_BASIN_MICM, 0);
	bench_one("scene 101^2 micm", &s);
	scene(&s, 101, GB_BASIN_MICM, 1);
	bench_one("scene 101^2 lazy", &s);
	scene(&s, 101, GB_BASIN_DIRECT, 0);
	bench_one("scene 101^2 direct", &s);
	if (!quick) {
		scene(&s, 303, GB_BASIN_MICM, 0);
		bench_one("scene 303^2 micm", &s);
	}
	if (big) {
		scene(&s, 303, GB_BASIN_DIRECT, 0);
		bench_one("scene 303^2 direct", &s);
	}
	n3 = quick ? 15 : 31;
	scene(&s, n3, GB_BASIN_MICM, 0);
	s.axis[0] = (gb_basin_axis){ -2, 2, n3 };
	bench_one(quick ? "grid 15^3 micm" : "grid 31^3 micm", &s);
	return 0;
}
