/*
 * test_ihb_cont.c: continuation on the IHB equations (gb_ihb_cont_run, core/ihb.h)
 * against continuation on the shooting equations (core/continuation.h, dop853 at rtol
 * 1e-12, corrector to 1e-10: the reference) and against shooting Newton point by point:
 *   - R- (winding -1, from (1, 3, 0) after 300 periods at gamma = 3.08), the 1T branch
 *     over [3.075, 3.09] at N = 192 and at N = 128 (steps of at most 0.004 in gamma):
 *     exactly one bifurcation on either, a period doubling; at N = 192 its gamma within
 *     1e-4 of the shooting continuation's (measured 3.08422310 against 3.08422642) and
 *     closer to it than at N = 128 (measured 3.08400676: the error falls with N), its
 *     multiplier within 1e-6 of -1 (located);
 *   - every point of the N = 192 branch: shooting Newton (1e-11) from the point's
 *     section state at its gamma converges within the point's own tail estimate of it
 *     (the same branch), and with the same stability unless within 1e-4 of the period
 *     doubling;
 *   - a bad spec (from >= to) is refused with the field named.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/continuation.h"
#include "core/ihb.h"
#include "core/shooting.h"
#include "tests/test.h"

static const gb_ode_opts opts = { .rtol = 1e-12, .atol = 1e-14 };

static const double x0[3] = { 1, 3, 0 };

/* The only period doubling of r, NULL when there is not exactly one bifurcation. */
static const gb_cont_bif *only_pd(const char *what, const gb_cont_result *r)
{
	GB_CHECK(r->nbif == 1 && r->bif[0].type == GB_CONT_PERIOD_DOUBLING,
		 "%s: one bifurcation, a period doubling (%d, first %s)", what, r->nbif,
		 r->nbif > 0 ? gb_cont_bif_name(r->bif[0].type) : "none");
	return r->nbif == 1 && r->bif[0].type == GB_CONT_PERIOD_DOUBLING ? &r->bif[0] : NULL;
}

static double shooting_pd(const gb_model *m)
{
	gb_cont_spec s;
	gb_cont_result r;
	gb_error err = {0};
	const gb_cont_bif *f;
	double end[6], p = NAN;

	memset(&s, 0, sizeof s);
	s.model = *m;
	s.method = &gb_stepper_dop853;
	s.ode = opts;
	GB_CHECK(gb_shooting_orbit(&s.model, s.method, &s.ode, x0, 300, 2, end, NULL, NULL,
				   &err) == GB_OK,
		 "transient: %s", err.msg);
	memcpy(s.x0, end + 3, sizeof s.x0);
	s.parameter = 8;
	s.from = 3.075;
	s.to = 3.09;
	s.q = 1;
	s.winding = -1;
	s.max_points = 100;
	s.max_q = 1;
	s.tol = 1e-10;
	GB_CHECK(gb_cont_run(&s, NULL, NULL, &r, &err) == GB_OK, "shooting continuation: %s",
		 err.msg);
	f = only_pd("shooting", &r);
	if (f != NULL)
		p = f->at.p;
	printf("shooting continuation: %d points, period doubling at gamma %.8f, %.2f s\n",
	       r.br[0].n, p, r.wall_s);
	gb_cont_result_clear(&r);
	return p;
}

/* The IHB branch at N harmonics into r; returns its period-doubling gamma. */
static double ihb_branch(const gb_model *m, int N, gb_cont_result *r)
{
	gb_ihb_cont_spec s;
	gb_error err = {0};
	double *g = malloc(2 * (size_t)(2 * N + 1) * sizeof *g), p = NAN;
	const gb_cont_bif *f;
	long w = 0;

	GB_CHECK(g != NULL, "memory");
	GB_CHECK(gb_ihb_guess_trajectory(m, x0, 300, 1, N, &gb_stepper_dop853, &opts, g, &w,
					 NULL, NULL, NULL, &err) == GB_OK, "guess: %s", err.msg);
	memset(&s, 0, sizeof s);
	s.model = *m;
	s.from = 3.075;
	s.to = 3.09;
	s.q = 1;
	s.N = N;
	s.winding = w;
	s.start = g;
	s.max_points = 100;
	s.dp_max = 0.004;
	s.tol = 1e-9;
	s.method = &gb_stepper_dop853;
	s.ode = opts;
	GB_CHECK(w == -1, "winding %ld", w);
	GB_CHECK(gb_ihb_cont_run(&s, NULL, NULL, r, &err) == GB_OK, "IHB continuation N %d: %s",
		 N, err.msg);
	f = only_pd("IHB", r);
	if (f != NULL) {
		p = f->at.p;
		GB_CHECK(f->located && fabs(f->mult[0] + 1) <= 1e-6,
			 "N %d: the multiplier %.12f within 1e-6 of -1", N, f->mult[0]);
	}
	printf("IHB continuation N %d: %d points (gamma %.5f .. %.5f, ends %s / %s), period "
	       "doubling at gamma %.8f, %.2f s\n", N, r->br[0].n, r->br[0].pt[0].p,
	       r->br[0].pt[r->br[0].n - 1].p, gb_cont_end_name(r->br[0].end[0]),
	       gb_cont_end_name(r->br[0].end[1]), p, r->wall_s);
	free(g);
	return p;
}

/* Shooting Newton from every point of the branch: the same orbit, the same stability. */
static void check_points(const gb_model *m0, const gb_cont_result *r, double pd)
{
	const gb_cont_branch *br = &r->br[0];
	double worst = 0;
	int k, i;

	for (k = 0; k < br->n; k++) {
		const gb_cont_point *pt = &br->pt[k];
		gb_shooting_spec s;
		gb_shooting_result sr;
		gb_error err = {0};
		double d = 0;

		memset(&s, 0, sizeof s);
		s.model = *m0;
		s.model.gamma = pt->p;
		s.q = 1;
		memcpy(s.guess, pt->x, sizeof s.guess);
		s.winding_given = 1;
		s.winding = -1;
		s.tol = 1e-11;
		s.max_iter = 50;
		s.method = &gb_stepper_dop853;
		s.ode = opts;
		GB_CHECK(gb_shooting_run(&s, NULL, NULL, &sr, &err) == GB_OK,
			 "shooting at gamma %.6f: %s", pt->p, err.msg);
		for (i = 0; i < 3; i++)
			d = fmax(d, fabs(i == 1 ? remainder(sr.section[i] - pt->x[i], 2 * M_PI)
					       : sr.section[i] - pt->x[i]));
		GB_CHECK(d <= pt->tail, "gamma %.6f: |IHB - shooting| %.3g within the tail %.3g",
			 pt->p, d, pt->tail);
		if (fabs(pt->p - pd) > 1e-4)
			GB_CHECK(pt->stable == sr.stable, "gamma %.6f: stable %d (shooting %d)",
				 pt->p, pt->stable, sr.stable);
		worst = fmax(worst, d / pt->tail);
		gb_shooting_result_clear(&sr);
	}
	printf("  %d points: |IHB - shooting| / tail at most %.3g\n", br->n, worst);
}

/* ---- checkpoints: a run resumed from a snapshot ends as the uninterrupted one ------ */

typedef struct ck_copy {
	gb_ihb_cont_snap snap;
	gb_cont_result res;
	gb_cont_point *pts, *p0;
	double *y, *t;
	int bside[GB_CONT_BIF_MAX];
	int taken;
} ck_copy;

typedef struct ck_catch {
	int calls[2];                   /* save calls by side */
	int at;                         /* copy the at-th of each side */
	ck_copy copy[2];
} ck_catch;

static void ck_save(const gb_ihb_cont_snap *sn, void *ctx)
{
	ck_catch *k = ctx;
	ck_copy *c = &k->copy[sn->side];

	if (++k->calls[sn->side] != k->at || c->taken)
		return;
	c->snap = *sn;
	c->res = *sn->res;
	c->pts = malloc((size_t)sn->np * sizeof *c->pts);
	memcpy(c->pts, sn->pts, (size_t)sn->np * sizeof *c->pts);
	if (sn->p0 != NULL) {
		c->p0 = malloc((size_t)sn->n0 * sizeof *c->p0);
		memcpy(c->p0, sn->p0, (size_t)sn->n0 * sizeof *c->p0);
	}
	c->y = malloc(sn->n * sizeof *c->y);
	c->t = malloc(sn->n * sizeof *c->t);
	memcpy(c->y, sn->y, sn->n * sizeof *c->y);
	memcpy(c->t, sn->t, sn->n * sizeof *c->t);
	memcpy(c->bside, sn->bside, (size_t)sn->res->nbif * sizeof *c->bside);
	c->snap.res = &c->res;
	c->snap.pts = c->pts;
	c->snap.p0 = c->p0;
	c->snap.y = c->y;
	c->snap.t = c->t;
	c->snap.bside = c->bside;
	c->taken = 1;
}

/* Every bit of two branches and their bifurcations (not the wall time): 1 when equal. */
static int same_cont(const gb_cont_result *a, const gb_cont_result *b)
{
	int k;

	if (a->nbranch != b->nbranch || a->nbif != b->nbif || a->maps != b->maps ||
	    a->stats.nfe != b->stats.nfe || a->br[0].n != b->br[0].n ||
	    a->br[0].end[0] != b->br[0].end[0] || a->br[0].end[1] != b->br[0].end[1])
		return 0;
	for (k = 0; k < a->br[0].n; k++) {
		const gb_cont_point *x = &a->br[0].pt[k], *y = &b->br[0].pt[k];

		if (memcmp(&x->p, &y->p, sizeof x->p) || memcmp(x->x, y->x, sizeof x->x) ||
		    memcmp(x->mult, y->mult, sizeof x->mult) || memcmp(&x->s, &y->s, sizeof x->s) ||
		    memcmp(x->tan, y->tan, sizeof x->tan) || memcmp(&x->tail, &y->tail, sizeof x->tail) ||
		    x->stable != y->stable || x->iterations != y->iterations)
			return 0;
	}
	for (k = 0; k < a->nbif; k++)
		if (memcmp(&a->bif[k].at.p, &b->bif[k].at.p, sizeof(double)) ||
		    memcmp(a->bif[k].mult, b->bif[k].mult, sizeof a->bif[k].mult) ||
		    a->bif[k].between != b->bif[k].between || a->bif[k].type != b->bif[k].type)
			return 0;
	return 1;
}

/*
 * The branch at N = 64 over [3.075, 3.09] (a period doubling), uninterrupted with a save
 * hook that copies its state at the 3rd step of each side; resumed from each copy, the
 * same bits (points, bifurcation, counters), with fewer monodromies of its own.
 */
static void check_resume(const gb_model *m)
{
	static ck_catch k;
	gb_ihb_cont_spec s;
	gb_cont_result r, r2;
	gb_error err = {0};
	const int N = 64;
	double *g = malloc(2 * (size_t)(2 * N + 1) * sizeof *g);
	long w = 0;
	int side;

	GB_CHECK(gb_ihb_guess_trajectory(m, x0, 300, 1, N, &gb_stepper_dop853, &opts, g, &w,
					 NULL, NULL, NULL, &err) == GB_OK, "guess: %s", err.msg);
	memset(&k, 0, sizeof k);
	k.at = 3;
	memset(&s, 0, sizeof s);
	s.model = *m;
	s.from = 3.075;
	s.to = 3.09;
	s.q = 1;
	s.N = N;
	s.winding = w;
	s.start = g;
	s.max_points = 100;
	s.dp_max = 0.004;
	s.tol = 1e-9;
	s.method = &gb_stepper_dop853;
	s.ode = opts;
	s.save = ck_save;
	s.save_ctx = &k;
	GB_CHECK(gb_ihb_cont_run(&s, NULL, NULL, &r, &err) == GB_OK, "uninterrupted: %s",
		 err.msg);
	printf("resume at N %d: %d points, %d bifurcations, %lu monodromies; saves by side %d "
	       "%d\n", N, r.br[0].n, r.nbif, r.maps, k.calls[0], k.calls[1]);
	s.save = NULL;
	for (side = 0; side < 2; side++) {
		ck_copy *c = &k.copy[side];

		GB_CHECK(c->taken, "a snapshot of side %d", side);
		if (!c->taken)
			continue;
		s.resume = &c->snap;
		memset(&err, 0, sizeof err);
		GB_CHECK(gb_ihb_cont_run(&s, NULL, NULL, &r2, &err) == GB_OK, "resumed on side %d: "
			 "%s", side, err.msg);
		GB_CHECK(same_cont(&r, &r2), "resumed on side %d: the same bits", side);
		GB_CHECK(c->res.maps > 0 && c->res.maps < r.maps, "side %d: the snapshot had made "
			 "%lu of %lu monodromies", side, c->res.maps, r.maps);
		gb_cont_result_clear(&r2);
		free(c->pts);
		free(c->p0);
		free(c->y);
		free(c->t);
	}
	gb_cont_result_clear(&r);
	free(g);
}

int main(void)
{
	gb_model m;
	gb_cont_result r;
	gb_ihb_cont_spec bad;
	gb_error err = {0};
	double ps, p192, p128, z[6] = { 0 };

	gb_model_init_paper(&m);
	m.gamma = 3.08;
	check_resume(&m);
	ps = shooting_pd(&m);
	p192 = ihb_branch(&m, 192, &r);
	GB_CHECK_ABS(p192, ps, 1e-4, "N 192: the period-doubling gamma against shooting");
	check_points(&m, &r, ps);
	gb_cont_result_clear(&r);
	p128 = ihb_branch(&m, 128, &r);
	gb_cont_result_clear(&r);
	GB_CHECK(fabs(p192 - ps) < fabs(p128 - ps), "the period-doubling gamma's error falls "
		 "from N 128 (%.3g) to 192 (%.3g)", fabs(p128 - ps), fabs(p192 - ps));

	memset(&bad, 0, sizeof bad);
	bad.model = m;
	bad.from = 3.09;
	bad.to = 3.075;
	bad.q = 1;
	bad.N = 1;
	bad.start = z;
	bad.max_points = 10;
	bad.tol = 1e-9;
	bad.method = &gb_stepper_dop853;
	GB_CHECK(gb_ihb_cont_run(&bad, NULL, NULL, &r, &err) == GB_EINVAL &&
		 strcmp(err.field, "continuation") == 0, "from >= to refused (%s)", err.field);
	gb_cont_result_clear(&r);
	return gb_test_done();
}
