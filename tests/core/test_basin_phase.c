/*
 * test_basin_phase.c: basins at a section phase other than 0 (core/basin.h, spec.phase).
 *
 * Scene: gamma 2.9 (R+ and R- coexist), x1 = 0, beta over [-pi, pi] (periodic), beta_dot
 * over [-3, 3], 31 x 31, section tau = 0.3 T.
 *   - MICM at phase 0.3 finds the two rotating attractors, verified; each attractor's
 *     point is the phase-0 attractor's point carried forward by 0.3 T on the true flow
 *     (gb_shooting_orbit: scalar dop853 at rtol 1e-10 from tau = 0, sampled at 3 T / 10):
 *     within 1e-7 (the shooting tolerance is 1e-10; the two sample times differ by an ulp);
 *   - the same at phase 0.3 by `direct` and by lazy MICM: the same attractors (points
 *     within 1e-8), >= 97 % of the labels agree with MICM and the fractions within 0.02
 *     (the boundary holds most of the cells at this resolution);
 *   - the phase-0.3 points are not section points of phase 0: at phase 0 their distance
 *     to the phase-0 attractor's points exceeds 0.1 (the phase is felt);
 *   - a torque (periodic, omega = eta, t_on 0): at phase 0.25 each periodic attractor's
 *     point closes after one period of the scalar map from tau = 0.25 T
 *     (gb_shooting_map_torque, rtol 1e-10): residual < 1e-7, while from tau = 0 it does not
 *     (> 1e-3); gb_basin_given_verify accepts the point at phase 0.25 and refuses it at 0;
 *   - the exact equilibrium (0, 0, 0) on a node at phase 0.3 (where Newton's matrix is
 *     singular to working precision: |mu| ~ 1e17): dropped as unstable, not kept as an
 *     unverified one-cell attractor; gamma = 0: the hanging equilibrium (0, pi, 0) on a
 *     node is the one attractor, verified, for micm and direct (check_equilibrium);
 *   - the multipliers' moduli are the same at phases 0 and 0.3 (the maps are conjugate);
 *   - invalid phases (-0.1, 1, NAN) are GB_EINVAL at "phase".
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/basin.h"
#include "core/shooting.h"
#include "tests/test.h"

static const gb_ode_opts tight = { .rtol = 1e-10, .atol = 1e-12 };

static void scene(gb_basin_spec *s, long n, gb_basin_method m, double phase)
{
	memset(s, 0, sizeof *s);
	gb_model_init_paper(&s->model);
	s->model.gamma = 2.9;
	s->axis[0] = (gb_basin_axis){ 0, 0, 1 };
	s->axis[1] = (gb_basin_axis){ -M_PI, M_PI, n };
	s->axis[2] = (gb_basin_axis){ -3, 3, n };
	s->method = m;
	s->phase = phase;
}

static double dist(const double *a, const double *b)
{
	return fmax(fabs(a[0] - b[0]), fmax(fabs(remainder(a[1] - b[1], 2 * M_PI)),
					    fabs(a[2] - b[2])));
}

/* The attractor with a point within tol of x, or -1. */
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

/* Labels of q against r by attractor identity; fractions' largest difference. */
static long agree_labels(const gb_basin_result *r, const gb_basin_result *q, double *fd)
{
	long c, agree = 0;
	int a;

	*fd = 0;
	for (c = 0; c < r->ncells; c++) {
		int l = r->labels[c] < 0 ? -1 : which(q, r->attr[r->labels[c]].points, 1e-8);

		agree += l == q->labels[c];
	}
	for (a = 0; a < r->nattr; a++) {
		int b = which(q, r->attr[a].points, 1e-8);

		*fd = fmax(*fd, fabs(r->attr[a].fraction - (b >= 0 ? q->attr[b].fraction : 0)));
	}
	return agree;
}

static void check_scene(void)
{
	const long n = 31;
	gb_basin_spec s;
	gb_basin_result r0, r, d, z;
	gb_error e;
	double fd;
	long agree;
	int a;

	/* phase 0 first: the attractors to carry forward */
	scene(&s, n, GB_BASIN_MICM, 0);
	s.lazy = 1;
	GB_CHECK(gb_basin_run(&s, NULL, NULL, &r0, &e) == GB_OK, "phase 0: %s", e.msg);
	scene(&s, n, GB_BASIN_MICM, 0.3);
	GB_CHECK(gb_basin_run(&s, NULL, NULL, &r, &e) == GB_OK, "micm at phase 0.3: %s", e.msg);
	printf("phase 0.3: %d attractors, unknown %ld, boundary share %.3f\n", r.nattr,
	       r.unknown, r.boundary_share);
	GB_CHECK(r0.nattr == 2 && r.nattr == 2, "two attractors at phases 0 and 0.3 (%d, %d)",
		 r0.nattr, r.nattr);
	for (a = 0; a < r0.nattr && r.nattr == 2; a++) {
		double orb[3 * 11];
		int b;

		GB_CHECK(gb_shooting_orbit(&s.model, &gb_stepper_dop853, &tight, r0.attr[a].points,
					   1, 11, orb, NULL, NULL, &e) == GB_OK, "orbit: %s", e.msg);
		b = which(&r, orb + 9, 1e-7);
		printf("  attractor %d (winding %+.0f): phase-0 point carried by 0.3 T is %.2e "
		       "from phase-0.3 attractor %d\n", a, r0.attr[a].winding,
		       b >= 0 ? dist(orb + 9, r.attr[b].points) : NAN, b);
		GB_CHECK(b >= 0 && r.attr[b].verified && r.attr[b].period == 1 &&
			 r.attr[b].turns == r0.attr[a].turns, "phase-0 attractor %d carried by "
			 "0.3 T is a verified phase-0.3 attractor with its winding", a);
		GB_CHECK(dist(r0.attr[a].points, r.attr[b < 0 ? 0 : b].points) > 0.1,
			 "the phase is felt: the two sections' points differ");
		GB_CHECK_REL(r.attr[b < 0 ? 0 : b].mult_max, r0.attr[a].mult_max, 1e-6,
			     "attractor %d: |mu| the same at both phases (conjugate maps)", a);
	}
	GB_CHECK(r.unknown == 1 && r.labels[15 * n + 15] == GB_BASIN_UNKNOWN &&
		 r.stats.candidates_dropped >= 1, "phase 0.3: only the exact equilibrium "
		 "(0, 0, 0) unlabelled, its candidate dropped as unstable (unknown %ld)",
		 r.unknown);
	scene(&s, n, GB_BASIN_DIRECT, 0.3);
	GB_CHECK(gb_basin_run(&s, NULL, NULL, &d, &e) == GB_OK, "direct at 0.3: %s", e.msg);
	agree = agree_labels(&r, &d, &fd);
	printf("phase 0.3, micm vs direct: %ld of %ld labels agree, fractions within %.4f\n",
	       agree, r.ncells, fd);
	GB_CHECK(d.nattr == 2 && agree >= 0.97 * r.ncells && fd <= 0.02,
		 "direct = micm at phase 0.3");
	scene(&s, n, GB_BASIN_MICM, 0.3);
	s.lazy = 1;
	GB_CHECK(gb_basin_run(&s, NULL, NULL, &z, &e) == GB_OK, "lazy at 0.3: %s", e.msg);
	agree = agree_labels(&r, &z, &fd);
	printf("phase 0.3, micm vs lazy: %ld of %ld labels agree, fractions within %.4f\n",
	       agree, r.ncells, fd);
	GB_CHECK(z.nattr == 2 && agree >= 0.97 * r.ncells && fd <= 0.02,
		 "lazy = micm at phase 0.3");
	gb_basin_result_clear(&z);
	gb_basin_result_clear(&d);
	gb_basin_result_clear(&r);
	gb_basin_result_clear(&r0);
}

static void check_torque(void)
{
	gb_basin_spec s;
	gb_basin_result r;
	gb_error e;
	int a, np = 0;

	scene(&s, 21, GB_BASIN_MICM, 0.25);
	s.lazy = 1;
	s.torque = (gb_torque){ .kind = GB_TORQUE_PERIODIC, .amplitude = 0.05,
				.omega = s.model.eta, .phase = 0.4 };
	GB_CHECK(gb_basin_run(&s, NULL, NULL, &r, &e) == GB_OK, "torque at phase 0.25: %s",
		 e.msg);
	for (a = 0; a < r.nattr; a++) {
		const gb_basin_attractor *t = &r.attr[a];
		const double T = gb_model_period(&s.model);
		double xe[3], xz[3], dz;
		gb_basin_attractor g;

		if (t->type != GB_BASIN_PERIODIC || t->period != 1)
			continue;
		np++;
		GB_CHECK(gb_shooting_map_torque(&s.model, &s.torque, &gb_stepper_dop853, &tight,
						0.25 * T, t->points, 1, NULL, xe, NULL, NULL, NULL,
						NULL, &e) == GB_OK, "map: %s", e.msg);
		GB_CHECK(gb_shooting_map_torque(&s.model, &s.torque, &gb_stepper_dop853, &tight,
						0, t->points, 1, NULL, xz, NULL, NULL, NULL, NULL,
						&e) == GB_OK, "map: %s", e.msg);
		dz = dist(xz, t->points);
		printf("  torque, attractor %d: closes from 0.25 T to %.2e, from 0 to %.2e\n", a,
		       dist(xe, t->points), dz);
		GB_CHECK(t->verified && dist(xe, t->points) < 1e-7 && dz > 1e-3,
			 "attractor %d a fixed point of the map from 0.25 T, not of the one from 0",
			 a);
		GB_CHECK(gb_basin_given_verify(&s.model, &s.torque, 0.25, t->points, 1, &g, &e) ==
			 GB_OK, "given at phase 0.25: %s", e.msg);
		free(g.points);
		GB_CHECK(gb_basin_given_verify(&s.model, &s.torque, 0, t->points, 1, &g, &e) ==
			 GB_EINVAL, "the same point given at phase 0: refused");
	}
	GB_CHECK(np >= 1, "a periodic attractor with the torque (%d)", np);
	gb_basin_result_clear(&r);
}

/*
 * gamma = 0 (no forcing): the hanging equilibrium (0, pi, 0) is on a grid node (beta = -pi
 * and pi), a stable fixed point of the map at any phase; (0, 0, 0), also on a node, is
 * unstable. One attractor, verified, its point (0, +-pi, 0) within 1e-9, |mu| as at phase
 * 0 (1e-6 relative), every cell but (0, 0, 0) in its basin.
 */
static void check_equilibrium(void)
{
	const long n = 21;
	gb_basin_spec s;
	gb_basin_result r, r0;
	gb_error e;
	const double hang[3] = { 0, M_PI, 0 };
	int m;

	for (m = 0; m < 2; m++) {
		scene(&s, n, m ? GB_BASIN_DIRECT : GB_BASIN_MICM, 0);
		s.model.gamma = 0;
		GB_CHECK(gb_basin_run(&s, NULL, NULL, &r0, &e) == GB_OK, "gamma 0: %s", e.msg);
		s.phase = 0.3;
		GB_CHECK(gb_basin_run(&s, NULL, NULL, &r, &e) == GB_OK, "gamma 0: %s", e.msg);
		printf("gamma 0, %s, phase 0.3: %d attractor(s), |mu| %.6g, unknown %ld\n",
		       m ? "direct" : "micm", r.nattr, r.nattr ? r.attr[0].mult_max : NAN,
		       r.unknown);
		GB_CHECK(r.nattr == 1 && r0.nattr == 1 && r.attr[0].verified &&
			 r.attr[0].type == GB_BASIN_PERIODIC && r.attr[0].period == 1 &&
			 r.attr[0].turns == 0 && dist(r.attr[0].points, hang) < 1e-9,
			 "gamma 0: the hanging equilibrium, verified, the one attractor");
		if (r.nattr == 1 && r0.nattr == 1)
			GB_CHECK_REL(r.attr[0].mult_max, r0.attr[0].mult_max, 1e-6, "gamma 0: "
				     "|mu| phase-invariant");
		GB_CHECK(r.unknown == 1 && r.labels[(n / 2) * n + n / 2] == GB_BASIN_UNKNOWN,
			 "gamma 0: only (0, 0, 0) unlabelled");
		gb_basin_result_clear(&r);
		gb_basin_result_clear(&r0);
	}
}

static void check_invalid(void)
{
	const double bad[3] = { -0.1, 1, NAN };
	gb_basin_spec s;
	gb_error e;
	int k;

	for (k = 0; k < 3; k++) {
		gb_basin *b;

		scene(&s, 5, GB_BASIN_DIRECT, bad[k]);
		b = gb_basin_new(&s, &e);
		GB_CHECK(b == NULL && e.code == GB_EINVAL && strcmp(e.field, "phase") == 0,
			 "phase %g refused at \"phase\"", bad[k]);
		gb_basin_free(b);
	}
}

int main(void)
{
	check_scene();
	check_torque();
	check_equilibrium();
	check_invalid();
	return gb_test_done();
}
