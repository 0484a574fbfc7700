/*
 * test_basin.c: basins of the stroboscopic map (core/basin.h) on the rotating pair.
 *
 * Scene: gamma 2.9 (R+ and R- coexist: period 1, winding +1 and -1; tests/figures
 * census), x1 = 0, beta over [-pi, pi] (periodic), beta_dot over [-3, 3], 41 x 41.
 *   - MICM finds exactly the two rotating attractors, each verified (shooting converged,
 *     every |mu| < 1), with windings +1 and -1, and their section points are those of an
 *     independent scalar run (gb_section_run, dop853 rtol 1e-10, 300 + 4 periods from the
 *     census starts (-2, -3, -3) and (-2, -3, 0)) within 1e-7;
 *   - the only unlabelled cell is the exact equilibrium (0, 0, 0) (a grid node: beta =
 *     -pi + 20 (2 pi / 40) = 0 exactly), an unstable orbit of the true map, dropped;
 *   - the rows beta = -pi and beta = pi (the same states modulo 2 pi) have the same labels;
 *   - labels against direct integration of 80 random cells by the scalar stepper
 *     (gb_section_run, rtol 1e-10, 60 periods, the end point within 1e-4 of an
 *     attractor's point): >= 99 % agree;
 *   - MICM against the method `direct` on every cell, and against lazy MICM (no phase 1:
 *     every node on demand): >= 99 % of the labels agree and the fractions within 0.01
 *     (the uncertainty of a label on the boundary, which holds 2/3 of the cells at this
 *     resolution);
 *   - halving the spacing (81 x 81): every coarse cell that changes label in the fine grid
 *     is a boundary cell of the coarse grid (a neighbour with another label);
 *   - a 3-D grid (25^3, x1 in [-2, 2]): labels against true integration of 1000 random
 *     cells (gb_basin_classify_state: capture near the attractors' points only, the map's
 *     labels unused): >= 99 % agree, and every one off the boundary; settling decided
 *     cells by their node image alone and by a sample in a box of fixed cells, and the
 *     histogram of periods counts every settled trajectory;
 *   - the phases run by hand with small tasks in reverse order give the labels of
 *     gb_basin_run (a small 3-D grid), so the tasks are independent;
 *   - a recurrent set (gamma 2.6, chaotic): found, verified, labelling every cell;
 *   - cancel: a progress callback that says stop gives GB_ECANCELED; invalid specs.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/basin.h"
#include "core/section.h"
#include "tests/test.h"

static void scene(gb_basin_spec *s, long n, gb_basin_method m)
{
	memset(s, 0, sizeof *s);
	gb_model_init_paper(&s->model);
	s->model.gamma = 2.9;
	s->axis[0] = (gb_basin_axis){ 0, 0, 1 };
	s->axis[1] = (gb_basin_axis){ -M_PI, M_PI, n };
	s->axis[2] = (gb_basin_axis){ -3, 3, n };
	s->method = m;
}

static double dist(const double *a, const double *b)
{
	return fmax(fabs(a[0] - b[0]), fmax(fabs(remainder(a[1] - b[1], 2 * M_PI)),
					    fabs(a[2] - b[2])));
}

/* The attractor whose point is within tol of x, or -1. */
static int which(const gb_basin_result *r, const double *x, double tol)
{
	int a;
	long k;

	for (a = 0; a < r->nattr; a++)
		for (k = 0; k < r->attr[a].npoints; k++)
			if (dist(x, r->attr[a].points + 3 * k) < tol)
				return a;
	return -1;
}

/* The last section point of a scalar dop853 run from x over `periods` periods. */
static int scalar_end(const gb_model *m, const double x[3], long periods, double out[3])
{
	gb_section_spec s;
	gb_section_result r;
	gb_status rc;

	memset(&s, 0, sizeof s);
	s.model = *m;
	memcpy(s.initial, x, sizeof s.initial);
	s.transient_periods = periods;
	s.sample_periods = 1;
	s.method = &gb_stepper_dop853;
	s.ode.rtol = 1e-10;
	s.ode.atol = 1e-12;
	rc = gb_section_run(&s, NULL, NULL, &r, NULL);
	if (rc == GB_OK)
		memcpy(out, r.x, 3 * sizeof *out);
	gb_section_result_clear(&r);
	return rc == GB_OK;
}

static int boundary_cell(const gb_basin_result *r, long i, long j)
{
	long n1 = r->shape[1], n2 = r->shape[2], di, dj;
	int l = r->labels[i * n2 + j];

	for (di = -1; di <= 1; di++)
		for (dj = -1; dj <= 1; dj++) {
			long ii = i + di, jj = j + dj;

			if (ii < 0)
				ii += n1 - 1;
			if (ii > n1 - 1)
				ii -= n1 - 1;
			if (jj < 0 || jj >= n2)
				continue;
			if (r->labels[ii * n2 + jj] != l)
				return 1;
		}
	return 0;
}

static double rnd(unsigned long long *st)
{
	*st = *st * 6364136223846793005ULL + 1442695040888963407ULL;
	return (double)(*st >> 11) * 0x1.0p-53;
}

static void check_scene(void)
{
	gb_basin_spec s;
	gb_basin_result r, d, f = { 0 };
	gb_error e;
	const double starts[2][3] = { { -2, -3, -3 }, { -2, -3, 0 } };
	long c, agree, i, j, changed = 0, off = 0;
	int a, k, plus = -1, minus = -1, ok = 0, tot = 0;
	unsigned long long st = 2024;

	scene(&s, 41, GB_BASIN_MICM);
	GB_CHECK(gb_basin_run(&s, NULL, NULL, &r, &e) == GB_OK, "micm scene: %s", e.msg);
	GB_CHECK(r.nattr == 2, "two attractors (got %d)", r.nattr);
	GB_CHECK(r.beta_periodic == 1, "beta periodic");
	for (a = 0; a < r.nattr; a++) {
		GB_CHECK(r.attr[a].type == GB_BASIN_PERIODIC && r.attr[a].period == 1,
			 "attractor %d periodic, period 1", a);
		GB_CHECK(r.attr[a].verified && r.attr[a].mult_max < 1, "attractor %d verified", a);
		GB_CHECK(r.attr[a].residual < 1e-9, "attractor %d shooting residual", a);
		if (r.attr[a].turns == 1)
			plus = a;
		if (r.attr[a].turns == -1)
			minus = a;
	}
	GB_CHECK(plus >= 0 && minus >= 0, "R+ (winding +1) and R- (winding -1) found");
	for (k = 0; k < 2 && plus >= 0 && minus >= 0; k++) {
		double x[3];
		int want = k == 0 ? plus : minus;

		GB_CHECK(scalar_end(&s.model, starts[k], 304, x), "scalar run");
		GB_CHECK(dist(x, r.attr[want].points) < 1e-7,
			 "the scalar run from census start %d ends on attractor %d (%g)", k, want,
			 dist(x, r.attr[want].points));
		GB_CHECK_ABS(r.attr[want].winding, k == 0 ? 1.0 : -1.0, 1e-15, "winding");
	}
	GB_CHECK(r.unknown == 1 && r.labels[(20 * 41) + 20] == GB_BASIN_UNKNOWN,
		 "only the equilibrium (0, 0, 0) unlabelled (unknown %ld)", r.unknown);
	GB_CHECK(r.stats.candidates_dropped >= 1, "the equilibrium's candidate dropped");
	for (j = 0, agree = 0; j < 41; j++)
		agree += r.labels[j] == r.labels[40 * 41 + j];
	GB_CHECK(agree == 41, "beta = -pi and pi rows agree (%ld of 41)", agree);
	GB_CHECK_ABS(r.attr[0].fraction + r.attr[1].fraction + (double)r.unknown / r.ncells, 1.0,
		     1e-12, "fractions add up");

	/* random cells against the scalar stepper */
	for (k = 0; k < 80; k++) {
		double x[3], y[3];
		int w;

		c = (long)(rnd(&st) * (double)r.ncells);
		if (r.labels[c] == GB_BASIN_UNKNOWN)
			continue;
		x[0] = 0;
		x[1] = -M_PI + (double)(c / 41) * (2 * M_PI / 40);
		x[2] = -3 + (double)(c % 41) * (6.0 / 40);
		if (!scalar_end(&s.model, x, 60, y))
			continue;
		w = which(&r, y, 1e-4);
		tot++;
		ok += w == r.labels[c];
	}
	GB_CHECK(tot >= 75 && ok >= 0.99 * tot, "random cells agree with the scalar stepper: %d of %d",
		 ok, tot);
	printf("random cells: %d of %d agree with the scalar stepper\n", ok, tot);

	/* MICM against direct */
	scene(&s, 41, GB_BASIN_DIRECT);
	GB_CHECK(gb_basin_run(&s, NULL, NULL, &d, &e) == GB_OK, "direct scene: %s", e.msg);
	GB_CHECK(d.nattr == 2, "direct: two attractors");
	if (d.nattr == 2 && r.nattr == 2) {
		for (c = 0, agree = 0; c < r.ncells; c++) {
			int l = r.labels[c] < 0 ? -1 : which(&d, r.attr[r.labels[c]].points, 1e-8);

			agree += l == d.labels[c];
		}
		GB_CHECK(agree >= 0.99 * r.ncells, "micm and direct labels agree: %ld of %ld", agree,
			 r.ncells);
		for (a = 0; a < 2; a++) {
			int b = which(&d, r.attr[a].points, 1e-8);

			GB_CHECK(b >= 0, "direct has micm's attractor %d", a);
			if (b >= 0)
				GB_CHECK_ABS(r.attr[a].fraction, d.attr[b].fraction, 0.01, "fraction %d", a);
		}
		printf("micm vs direct: %ld of %ld labels agree; fractions %.4f %.4f / %.4f %.4f\n",
		       agree, r.ncells, r.attr[0].fraction, r.attr[1].fraction,
		       d.attr[which(&d, r.attr[0].points, 1e-8)].fraction,
		       d.attr[which(&d, r.attr[1].points, 1e-8)].fraction);
	}

	/* lazy MICM (every node on demand) against MICM with phase 1 */
	scene(&s, 41, GB_BASIN_MICM);
	s.lazy = 1;
	gb_basin_result_clear(&f);
	GB_CHECK(gb_basin_run(&s, NULL, NULL, &f, &e) == GB_OK, "lazy scene: %s", e.msg);
	GB_CHECK(f.nattr == 2 && f.stats.node_images >= r.ncells, "lazy: two attractors, nodes made");
	if (f.nattr == 2 && r.nattr == 2) {
		for (c = 0, agree = 0; c < r.ncells; c++) {
			int l = r.labels[c] < 0 ? -1 : which(&f, r.attr[r.labels[c]].points, 1e-8);

			agree += l == f.labels[c];
		}
		GB_CHECK(agree >= 0.99 * r.ncells, "micm and lazy labels agree: %ld of %ld", agree,
			 r.ncells);
		for (a = 0; a < 2; a++)
			GB_CHECK_ABS(r.attr[a].fraction,
				     f.attr[which(&f, r.attr[a].points, 1e-8)].fraction, 0.01,
				     "lazy fraction %d", a);
		printf("micm vs lazy: %ld of %ld labels agree (lazy: %ld nodes, %ld off the plane)\n",
		       agree, r.ncells, f.stats.node_images, f.stats.lazy_images);
	}
	gb_basin_result_clear(&f);

	/* halving the spacing: changes only on the coarse grid's boundary */
	scene(&s, 81, GB_BASIN_MICM);
	GB_CHECK(gb_basin_run(&s, NULL, NULL, &f, &e) == GB_OK, "fine scene: %s", e.msg);
	GB_CHECK(f.nattr == 2, "fine: two attractors");
	if (f.nattr == 2 && r.nattr == 2) {
		for (i = 0; i < 41; i++)
			for (j = 0; j < 41; j++) {
				int lc = r.labels[i * 41 + j], lf = f.labels[(2 * i) * 81 + 2 * j];
				int m = lc < 0 ? -1 : which(&f, r.attr[lc].points, 1e-8);

				if (m != lf) {
					changed++;
					off += !boundary_cell(&r, i, j);
				}
			}
		GB_CHECK(off == 0, "cells that change with the spacing are boundary cells (%ld of %ld not)",
			 off, changed);
		printf("halving the spacing: %ld of 1681 cells change, all on the boundary (%ld "
		       "boundary cells)\n", changed, r.boundary);
	}
	gb_basin_result_clear(&r);
	gb_basin_result_clear(&d);
	gb_basin_result_clear(&f);
}

/* Has cell c a neighbour (3^3 - 1, beta wrapping) of another label? */
static int boundary_cell3(const gb_basin_result *r, long c)
{
	const long *n = r->shape;
	long i0 = c / (n[1] * n[2]), i1 = (c / n[2]) % n[1], i2 = c % n[2];
	int d0, d1, d2;

	for (d0 = -1; d0 <= 1; d0++)
		for (d1 = -1; d1 <= 1; d1++)
			for (d2 = -1; d2 <= 1; d2++) {
				long j0 = i0 + d0, j1 = i1 + d1, j2 = i2 + d2;

				if (j1 < 0)
					j1 += n[1] - 1;
				else if (j1 > n[1] - 1)
					j1 -= n[1] - 1;
				if (j0 < 0 || j0 >= n[0] || j2 < 0 || j2 >= n[2])
					continue;
				if (r->labels[(j0 * n[1] + j1) * n[2] + j2] != r->labels[c])
					return 1;
			}
	return 0;
}

/*
 * A 3-D grid against true integration of random cells. The basin is run by hand to keep
 * it for gb_basin_classify_state, which integrates a state until it is captured near an
 * attractor's points (the map's labels unused): an independent label.
 */
static void check_grid3(void)
{
	gb_basin_spec s;
	gb_basin_result r;
	gb_basin *b;
	gb_error e;
	gb_status rc = GB_OK;
	unsigned long long st = 77;
	long k, ok = 0, tot = 0, inner = 0, inner_ok = 0, hist = 0;
	size_t n, t;

	scene(&s, 25, GB_BASIN_MICM);
	s.axis[0] = (gb_basin_axis){ -2, 2, 25 };
	b = gb_basin_new(&s, &e);
	GB_CHECK(b != NULL, "new 25^3");
	if (b == NULL)
		return;
	n = gb_basin_image_tasks(b);
	for (t = 0; t < n && rc == GB_OK; t++)
		rc = gb_basin_image_task(b, t, NULL, NULL, &e);
	if (rc == GB_OK)
		rc = gb_basin_map(b, NULL, NULL, &e);
	while (rc == GB_OK && (n = gb_basin_settle_tasks(b)) > 0) {
		for (t = 0; t < n && rc == GB_OK; t++)
			rc = gb_basin_settle_task(b, t, NULL, NULL, &e);
		if (rc == GB_OK)
			rc = gb_basin_settle_reduce(b, NULL, NULL, &e);
	}
	GB_CHECK(rc == GB_OK && gb_basin_result_get(b, &r, &e) == GB_OK, "25^3: %s", e.msg);
	if (rc != GB_OK) {
		gb_basin_free(b);
		return;
	}
	GB_CHECK(r.nattr == 2, "25^3: R+ and R- (got %d attractors)", r.nattr);
	for (k = 0; k < 1000; k++) {
		double x[3];
		long c = (long)(rnd(&st) * (double)r.ncells);
		int lab, bd;

		gb_basin_cell_state(b, c, x);
		if (gb_basin_classify_state(b, x, &lab, &e) != GB_OK)
			continue;
		bd = boundary_cell3(&r, c);
		tot++;
		ok += lab == r.labels[c];
		inner += !bd;
		inner_ok += !bd && lab == r.labels[c];
	}
	GB_CHECK(tot == 1000 && ok >= 0.99 * tot, "25^3: labels agree with true integration: %ld "
		 "of %ld", ok, tot);
	GB_CHECK(inner_ok == inner, "25^3: off the boundary all agree: %ld of %ld", inner_ok, inner);
	GB_CHECK(r.stats.by_image > 0 && r.stats.by_basin > 0, "25^3: settled by node images "
		 "(%ld) and by boxes of fixed cells (%ld)", r.stats.by_image, r.stats.by_basin);
	for (k = 0; k < GB_BASIN_PHIST; k++)
		hist += r.stats.periods_hist[k];
	GB_CHECK(hist == r.stats.by_attractor + r.stats.by_basin + r.stats.by_image +
		 r.stats.by_period && hist == r.stats.settled + (long)r.stats.groups,
		 "25^3: every settled trajectory counted once (%ld, settled %ld + groups %ld)",
		 hist, r.stats.settled, r.stats.groups);
	printf("3-D grid 25^3: %ld of %ld random cells agree with true integration (%ld of %ld "
	       "off the boundary); boundary share %.3f, settled %ld (image %ld, box/basin %ld, "
	       "attractor %ld), periods %ld\n", ok, tot, inner_ok, inner, r.boundary_share,
	       r.stats.settled, r.stats.by_image, r.stats.by_basin, r.stats.by_attractor,
	       r.stats.periods);
	gb_basin_result_clear(&r);
	gb_basin_free(b);
}

/* The phases by hand, small tasks in reverse order, against gb_basin_run. */
static void check_tasks(void)
{
	gb_basin_spec s;
	gb_basin_result r, q;
	gb_basin *b;
	gb_error e;
	size_t k, n;
	gb_status rc = GB_OK;
	long c, same = 0;

	scene(&s, 17, GB_BASIN_MICM);
	s.axis[0] = (gb_basin_axis){ -1, 1, 5 };
	s.axis[2] = (gb_basin_axis){ -2, 2, 9 };
	GB_CHECK(gb_basin_run(&s, NULL, NULL, &r, &e) == GB_OK, "3-D grid: %s", e.msg);
	s.task_cells = 50;
	b = gb_basin_new(&s, &e);
	GB_CHECK(b != NULL, "new");
	if (b == NULL)
		return;
	n = gb_basin_image_tasks(b);
	GB_CHECK(n == (5 * 17 * 9 + 49) / 50, "image tasks (%zu)", n);
	for (k = n; k-- > 0 && rc == GB_OK;)
		rc = gb_basin_image_task(b, k, NULL, NULL, &e);
	if (rc == GB_OK)
		rc = gb_basin_map(b, NULL, NULL, &e);
	while (rc == GB_OK && (n = gb_basin_settle_tasks(b)) > 0) {
		for (k = n; k-- > 0 && rc == GB_OK;)
			rc = gb_basin_settle_task(b, k, NULL, NULL, &e);
		if (rc == GB_OK)
			rc = gb_basin_settle_reduce(b, NULL, NULL, &e);
	}
	GB_CHECK(rc == GB_OK, "phases: %s", e.msg);
	GB_CHECK(gb_basin_result_get(b, &q, &e) == GB_OK, "get");
	for (c = 0; c < r.ncells; c++)
		same += r.labels[c] == q.labels[c];
	GB_CHECK(same == r.ncells && q.nattr == r.nattr,
		 "reverse-order small tasks give the same labels (%ld of %ld)", same, r.ncells);
	GB_CHECK(q.stats.node_images == r.stats.node_images, "same node images");
	printf("3-D grid 5 x 17 x 9: %d attractors, boundary share %.3f, %ld nodes, %ld settled\n",
	       r.nattr, r.boundary_share, r.stats.node_images, r.stats.settled);
	gb_basin_free(b);
	gb_basin_result_clear(&r);
	gb_basin_result_clear(&q);
}

/*
 * Phase 1 in pieces (gb_basin_image_range, as `gimbal run --mpi` slabs): on a gb_basin of
 * node images only, the pieces [0, 256) and [256, N) give the bits and the step count of
 * one piece [0, N) (the lockstep blocks are the same); loaded into a full basin
 * (gb_basin_image_load) instead of the image tasks, the labels, the attractors and the
 * counts are gb_basin_run's. A piece off the 128-cell blocks, or of a direct grid, is
 * refused.
 */
static void check_image_pieces(void)
{
	gb_basin_spec s, so;
	gb_basin_result r, q;
	gb_basin *bo, *b;
	gb_error e;
	double *D1, *D2;
	uint8_t *S1, *S2;
	unsigned long st1 = 0, st2 = 0;
	gb_status rc;
	size_t k, n;
	long c, N, same = 0;

	scene(&s, 17, GB_BASIN_MICM);
	s.axis[0] = (gb_basin_axis){ -1, 1, 5 };
	s.axis[2] = (gb_basin_axis){ -2, 2, 9 };
	N = 5 * 17 * 9;
	GB_CHECK(gb_basin_run(&s, NULL, NULL, &r, &e) == GB_OK, "3-D grid: %s", e.msg);
	so = s;
	so.images_only = 1;
	bo = gb_basin_new(&so, &e);
	D1 = malloc(3 * (size_t)N * sizeof *D1);
	D2 = malloc(3 * (size_t)N * sizeof *D2);
	S1 = malloc((size_t)N);
	S2 = malloc((size_t)N);
	GB_CHECK(bo != NULL && D1 && D2 && S1 && S2, "new (images only)");
	if (bo == NULL || !D1 || !D2 || !S1 || !S2)
		goto out;
	rc = gb_basin_image_range(bo, 0, N, D1, S1, &st1, NULL, NULL, &e);
	GB_CHECK(rc == GB_OK, "one piece: %s", e.msg);
	rc = gb_basin_image_range(bo, 256, N, D2 + 3 * 256, S2 + 256, &st2, NULL, NULL, &e);
	if (rc == GB_OK)
		rc = gb_basin_image_range(bo, 0, 256, D2, S2, &st2, NULL, NULL, &e);
	GB_CHECK(rc == GB_OK, "two pieces: %s", e.msg);
	GB_CHECK(memcmp(D1, D2, 3 * (size_t)N * sizeof *D1) == 0 &&
		 memcmp(S1, S2, (size_t)N) == 0 && st1 == st2,
		 "two pieces give one piece's bits and steps (%lu, %lu)", st1, st2);
	GB_CHECK(gb_basin_image_range(bo, 1, 129, D2, S2, &st2, NULL, NULL, &e) == GB_EINVAL,
		 "a piece off the blocks refused");
	GB_CHECK(gb_basin_map(bo, NULL, NULL, &e) == GB_EINVAL, "no map on images only");
	b = gb_basin_new(&s, &e);
	GB_CHECK(b != NULL, "new");
	if (b == NULL)
		goto out;
	rc = gb_basin_image_load(b, 256, N, D1 + 3 * 256, S1 + 256, st1 / 2, &e);
	if (rc == GB_OK)
		rc = gb_basin_image_load(b, 0, 256, D1, S1, st1 - st1 / 2, &e);
	if (rc == GB_OK)
		rc = gb_basin_map(b, NULL, NULL, &e);
	while (rc == GB_OK && (n = gb_basin_settle_tasks(b)) > 0) {
		for (k = 0; k < n && rc == GB_OK; k++)
			rc = gb_basin_settle_task(b, k, NULL, NULL, &e);
		if (rc == GB_OK)
			rc = gb_basin_settle_reduce(b, NULL, NULL, &e);
	}
	GB_CHECK(rc == GB_OK, "loaded, then the phases: %s", e.msg);
	GB_CHECK(gb_basin_result_get(b, &q, &e) == GB_OK, "get");
	for (c = 0; c < r.ncells; c++)
		same += r.labels[c] == q.labels[c];
	GB_CHECK(same == r.ncells && q.nattr == r.nattr && q.stats.steps == r.stats.steps &&
		 q.stats.node_images == r.stats.node_images && q.stats.settled == r.stats.settled,
		 "loaded pieces give gb_basin_run's labels (%ld of %ld) and counts", same,
		 r.ncells);
	GB_CHECK(gb_basin_image_load(b, 0, 256, D1, S1, 0, &e) == GB_EINVAL,
		 "no load after the map");
	gb_basin_result_clear(&q);
	gb_basin_free(b);
	s.method = GB_BASIN_DIRECT;
	b = gb_basin_new(&s, &e);
	GB_CHECK(b != NULL && gb_basin_image_range(b, 0, 128, D2, S2, &st2, NULL, NULL, &e) ==
		 GB_EINVAL, "no pieces of a direct grid");
	gb_basin_free(b);
out:
	free(D1);
	free(D2);
	free(S1);
	free(S2);
	gb_basin_free(bo);
	gb_basin_result_clear(&r);
}

/*
 * A recurrent set: at gamma 2.6 the census (tests/figures) finds no period from any start
 * (a chaotic tumbling set). A 9 x 9 scene by `direct` with max_periods 100 finds one
 * attractor, recurrent and verified (it revisits itself), labelling every cell; the
 * scalar stepper from one cell over 300 + 64 periods finds no period either.
 */
static void check_recurrent(void)
{
	gb_basin_spec s;
	gb_basin_result r;
	gb_section_spec ss;
	gb_section_result sr;
	gb_error e;

	scene(&s, 9, GB_BASIN_DIRECT);
	s.model.gamma = 2.6;
	s.max_periods = 100;
	GB_CHECK(gb_basin_run(&s, NULL, NULL, &r, &e) == GB_OK, "gamma 2.6: %s", e.msg);
	GB_CHECK(r.nattr == 1 && r.attr[0].type == GB_BASIN_RECURRENT && r.attr[0].verified,
		 "one recurrent set (got %d attractors)", r.nattr);
	GB_CHECK(r.unknown == 0 && r.nattr >= 1 && r.attr[0].cells == r.ncells,
		 "every cell in its basin");
	memset(&ss, 0, sizeof ss);
	ss.model = s.model;
	ss.initial[1] = 1;
	ss.transient_periods = 300;
	ss.sample_periods = 64;
	ss.method = &gb_stepper_dop853;
	ss.ode.rtol = 1e-10;
	ss.ode.atol = 1e-12;
	GB_CHECK(gb_section_run(&ss, NULL, NULL, &sr, NULL) == GB_OK && sr.period == 0,
		 "the scalar run finds no period");
	gb_section_result_clear(&sr);
	gb_basin_result_clear(&r);
}

static int stop_after(double f, void *ctx)
{
	int *n = ctx;

	(void)f;
	return ++*n > 3;
}

static void check_cancel_invalid(void)
{
	gb_basin_spec s;
	gb_basin_result r;
	gb_error e;
	int calls = 0, m;

	for (m = 0; m < 2; m++) {
		calls = 0;
		scene(&s, 41, m ? GB_BASIN_DIRECT : GB_BASIN_MICM);
		GB_CHECK(gb_basin_run(&s, stop_after, &calls, &r, &e) == GB_ECANCELED,
			 "canceled (method %d)", m);
	}
	scene(&s, 0, GB_BASIN_MICM);
	GB_CHECK(gb_basin_run(&s, NULL, NULL, &r, &e) == GB_EINVAL &&
		 strcmp(e.field, "grid/beta") == 0, "count 0 names grid/beta");
	scene(&s, 11, GB_BASIN_MICM);
	s.axis[2] = (gb_basin_axis){ 3, -3, 11 };
	GB_CHECK(gb_basin_run(&s, NULL, NULL, &r, &e) == GB_EINVAL &&
		 strcmp(e.field, "grid/beta_dot") == 0, "from > to names grid/beta_dot");
	scene(&s, 11, GB_BASIN_MICM);
	s.model.J11 = -1;
	GB_CHECK(gb_basin_run(&s, NULL, NULL, &r, &e) == GB_EINVAL &&
		 strncmp(e.field, "model", 5) == 0, "bad model");
}

int main(void)
{
	check_scene();
	check_grid3();
	check_tasks();
	check_image_pieces();
	check_recurrent();
	check_cancel_invalid();
	return gb_test_done();
}
