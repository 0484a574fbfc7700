/*
 * test_basin_torque.c: basins of the stroboscopic map with an open-loop torque
 * (core/basin.h: the spec's torque in the batched stepper's lanes and in the shooting of
 * candidates).
 *
 * Scene: gamma 2.9 (the rotating pair R+ and R- of test_basin.c), x1 = 0, beta over
 * [-pi, pi] (periodic), beta_dot over [-3, 3], 25 x 25, with a constant torque
 * m = 0.0002 (MODEL.md's v = ... - J11 m: it favours negative beta_dot). Both rotating
 * orbits survive it (70 / 30 per cent of the cells, from 36 / 64 without); m = 0.0005
 * already leaves R- or R+ alone (R+ is born at a fold at gamma 2.896, just below 2.9,
 * and the torque moves the fold), and m = 0.003 .. 0.005 a 2T rotating orbit (winding
 * -1 per T: the test that made the history's turns count across rounds, basin.c).
 *   - every attractor found is verified (shooting with the torque converged, |mu| < 1),
 *     and its section points are reached by an independent scalar run with the same
 *     torque (gb_section_run, dop853 rtol 1e-10) from a cell of its basin, within 1e-6;
 *   - labels against direct scalar integration with the torque of 40 random cells
 *     (200 periods, the end within 1e-4 of an attractor's point: the 2T orbit's
 *     multiplier is 0.74, so 60 periods are not enough): >= 95 % agree (a cell on
 *     the boundary, more than half of them at this resolution, may go either way between
 *     two integrators' rounding);
 *   - MICM against the method `direct` on every cell: >= 97 % of the labels agree;
 *   - the torque is felt: the basin fractions differ from the scene without it by more
 *     than 0.1 (measured 0.34); two attractors, both verified;
 *   - m = 0.005 on a 9 x 9 grid: the 2T orbit (turns -2) is verified;
 *   - a periodic torque at omega = 2 eta (T-periodic) is accepted; t_on > 0 and an omega
 *     whose period does not divide T are refused (GB_EINVAL, err->field torque/...).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/basin.h"
#include "core/section.h"
#include "tests/test.h"

static void scene(gb_basin_spec *s, long n, gb_basin_method m, double mt)
{
	memset(s, 0, sizeof *s);
	gb_model_init_paper(&s->model);
	s->model.gamma = 2.9;
	s->axis[0] = (gb_basin_axis){ 0, 0, 1 };
	s->axis[1] = (gb_basin_axis){ -M_PI, M_PI, n };
	s->axis[2] = (gb_basin_axis){ -3, 3, n };
	s->method = m;
	if (mt != 0) {
		s->torque.kind = GB_TORQUE_CONSTANT;
		s->torque.amplitude = mt;
	}
}

static double dist(const double *a, const double *b)
{
	return fmax(fabs(a[0] - b[0]), fmax(fabs(remainder(a[1] - b[1], 2 * M_PI)),
					    fabs(a[2] - b[2])));
}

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

/* The last section point of a scalar dop853 run with the torque over `periods`. */
static int scalar_end(const gb_basin_spec *b, const double x[3], long periods, double out[3])
{
	gb_section_spec s;
	gb_section_result r;
	gb_status rc;

	memset(&s, 0, sizeof s);
	s.model = b->model;
	s.torque = b->torque;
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

static double rnd(unsigned long long *st)
{
	*st = *st * 6364136223846793005ULL + 1442695040888963407ULL;
	return (double)(*st >> 11) * 0x1.0p-53;
}

static void cell_state(const gb_basin_spec *s, long i, long j, double x[3])
{
	long n = s->axis[1].count;

	x[0] = 0;
	x[1] = s->axis[1].from + (s->axis[1].to - s->axis[1].from) * (double)i / (double)(n - 1);
	x[2] = s->axis[2].from + (s->axis[2].to - s->axis[2].from) * (double)j / (double)(n - 1);
}

static void check_scene(void)
{
	const long n = 25;
	gb_basin_spec s, s0;
	gb_basin_result r, d, r0;
	gb_error e;
	long c, agree = 0;
	int a, k, ok = 0, tot = 0;
	unsigned long long st = 7;
	double fd = 0;

	scene(&s, n, GB_BASIN_MICM, 0.0002);
	GB_CHECK(gb_basin_run(&s, NULL, NULL, &r, &e) == GB_OK, "micm with a torque: %s", e.msg);
	printf("torque: %d attractors, %ld unknown, boundary share %.3f\n", r.nattr,
	       r.unknown, r.boundary_share);
	GB_CHECK(r.nattr == 2, "the rotating pair survives the torque (%d)", r.nattr);
	for (a = 0; a < r.nattr; a++) {
		double x[3], end[3];
		long cc;

		printf("  attractor %d: type %d period %d winding %.3g, fraction %.3f, |mu| %.3g\n",
		       a, r.attr[a].type, r.attr[a].period, r.attr[a].winding, r.attr[a].fraction,
		       r.attr[a].mult_max);
		GB_CHECK(r.attr[a].verified, "attractor %d verified", a);
		for (cc = 0; cc < r.ncells && r.labels[cc] != a; cc++)
			;
		if (cc == r.ncells || r.attr[a].type != GB_BASIN_PERIODIC)
			continue;
		cell_state(&s, cc / n, cc % n, x);
		GB_CHECK(scalar_end(&s, x, 300 + r.attr[a].period, end), "scalar run");
		GB_CHECK(which(&r, end, 1e-6) == a, "attractor %d: the scalar run with the torque "
			 "from cell %ld reaches its points", a, cc);
	}
	for (k = 0; k < 40; k++) {
		long i = (long)(rnd(&st) * n), j = (long)(rnd(&st) * n);
		double x[3], end[3];
		int lab = r.labels[i * n + j];

		cell_state(&s, i, j, x);
		if (lab < 0 || !scalar_end(&s, x, 200, end))
			continue;
		tot++;
		ok += which(&r, end, 1e-4) == lab;
	}
	printf("scalar check: %d of %d cells agree\n", ok, tot);
	GB_CHECK(tot >= 35 && ok >= 0.95 * tot, "labels = direct scalar integration with the "
		 "torque: %d of %d", ok, tot);
	scene(&s, n, GB_BASIN_DIRECT, 0.0002);
	GB_CHECK(gb_basin_run(&s, NULL, NULL, &d, &e) == GB_OK, "direct with a torque: %s",
		 e.msg);
	for (c = 0; c < r.ncells; c++) {
		int ld = d.labels[c], lr = r.labels[c];

		agree += (ld < 0 && lr < 0) || (ld >= 0 && lr >= 0 &&
						which(&r, d.attr[ld].points, 1e-5) == lr);
	}
	printf("micm vs direct: %ld of %ld agree\n", agree, r.ncells);
	GB_CHECK(agree >= 0.97 * r.ncells, "micm = direct on %ld of %ld cells", agree, r.ncells);
	scene(&s0, n, GB_BASIN_MICM, 0);
	GB_CHECK(gb_basin_run(&s0, NULL, NULL, &r0, &e) == GB_OK, "no torque: %s", e.msg);
	for (a = 0; a < r0.nattr; a++) {
		int b2 = -1;

		for (k = 0; k < r.nattr; k++)
			if (r.attr[k].period == r0.attr[a].period &&
			    r.attr[k].winding == r0.attr[a].winding)
				b2 = k;
		fd = fmax(fd, fabs(r0.attr[a].fraction - (b2 >= 0 ? r.attr[b2].fraction : 0)));
	}
	printf("largest change of a fraction by the torque: %.3f\n", fd);
	GB_CHECK(fd > 0.1, "the torque is felt (%.3g)", fd);
	gb_basin_result_clear(&r0);
	gb_basin_result_clear(&d);
	gb_basin_result_clear(&r);
}

/* m = 0.005: one 2T orbit turning -1 per T; its turns (-2 over the cycle) span two
 * settling rounds: counted, so shooting converges and verifies it. */
static void check_period2(void)
{
	gb_basin_spec s;
	gb_basin_result r;
	gb_error e;

	scene(&s, 9, GB_BASIN_DIRECT, 0.005);
	GB_CHECK(gb_basin_run(&s, NULL, NULL, &r, &e) == GB_OK, "m 0.005: %s", e.msg);
	GB_CHECK(r.nattr == 1 && r.attr[0].period == 2 && r.attr[0].turns == -2 &&
		 r.attr[0].verified, "a verified 2T orbit with turns -2 (%d attractors, period "
		 "%d, turns %ld, verified %d)", r.nattr, r.nattr ? r.attr[0].period : 0,
		 r.nattr ? r.attr[0].turns : 0, r.nattr ? r.attr[0].verified : 0);
	gb_basin_result_clear(&r);
}

static void check_invalid(void)
{
	gb_basin_spec s;
	gb_basin_result r;
	gb_error e;

	scene(&s, 5, GB_BASIN_DIRECT, 0.05);
	s.torque.t_on = 1;
	memset(&e, 0, sizeof e);
	GB_CHECK(gb_basin_run(&s, NULL, NULL, &r, &e) == GB_EINVAL &&
		 strcmp(e.field, "torque/t_on") == 0, "t_on > 0 refused (%s)", e.field);
	scene(&s, 5, GB_BASIN_DIRECT, 0);
	s.torque.kind = GB_TORQUE_PERIODIC;
	s.torque.amplitude = 0.05;
	s.torque.omega = 0.5 * s.model.eta;
	memset(&e, 0, sizeof e);
	GB_CHECK(gb_basin_run(&s, NULL, NULL, &r, &e) == GB_EINVAL &&
		 strcmp(e.field, "torque/omega") == 0, "omega = eta / 2 refused (%s)", e.field);
	s.torque.omega = 2 * s.model.eta;
	s.axis[1] = (gb_basin_axis){ -M_PI, M_PI, 5 };
	GB_CHECK(gb_basin_run(&s, NULL, NULL, &r, &e) == GB_OK, "omega = 2 eta: %s", e.msg);
	gb_basin_result_clear(&r);
}

int main(void)
{
	check_scene();
	check_period2();
	check_invalid();
	return gb_test_done();
}
