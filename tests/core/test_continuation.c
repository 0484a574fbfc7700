/*
 * test_continuation.c: pseudo-arclength continuation in gamma (core/continuation.h),
 * checked against the crossing multipliers, against section runs on either side of the
 * bifurcations, and against the project's bifurcation scan (tests/figures/REPORT.md,
 * follow mode, step 0.001: R+ period 1 on [2.865, 3.053], 2 from 3.054, 4 from 3.064, 8
 * at 3.066; R- period 1 on [2.896, 3.083], 2 from 3.084, 4 from 3.095):
 *   - R+ (winding +1, from (-2, -3, -3) after 300 periods at gamma = 2.95) over
 *     [2.86, 3.08] with switching up to 4T: one fold, its multiplier within 1e-6 of +1
 *     (by construction: located to 1e-10), its gamma within 1.5e-3 of the scan's end of
 *     R+ (2.865, one scan step plus the half step), and the branch turns there (dp of
 *     the tangent changes sign, stable on one side, a multiplier above 1 on the other);
 *     the period doubling's multiplier within 1e-6 of -1, its gamma within 1.5e-3 of
 *     3.054, and section runs 2e-3 below and above it (from the branch's orbit, 400
 *     periods) find period 1 below and 2 above; the 2T branch starts there (winding 2),
 *     holds a stable point whose section run (200 periods) returns to it within 1e-7
 *     (the attractor; a contraction of |mu| <= 0.6 per 2T leaves < 1e-20 of the 1e-12
 *     integration error), and its own period doubling lies within 1.5e-3 of 3.064;
 *   - R- (winding -1, from (1, 3, 0)) over [2.86, 3.10] up to 2T: fold within 1.5e-3 of
 *     2.896, period doubling within 1.5e-3 of 3.084, the 2T branch's period doubling
 *     within 1.5e-3 of 3.095; the unstable side of the fold passes through the saddle
 *     that core/shooting finds at gamma = 2.9 (multiplier 2.148033, test_shooting): Newton
 *     at 2.9 from the linear interpolation between the two branch points around it
 *     converges within 1e-2 of it (the chord error of one step, measured 1.2e-3), to a
 *     multiplier within 1e-5 of 2.148033;
 *   - bad specs are refused with the field named.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/continuation.h"
#include "core/section.h"
#include "core/shooting.h"
#include "tests/test.h"

static const gb_ode_opts opts = { .rtol = 1e-12, .atol = 1e-14 };

static void spec_init(gb_cont_spec *s, const double x0[3], long w, double to, int max_q)
{
	gb_error err = {0};
	double end[6];

	memset(s, 0, sizeof *s);
	gb_model_init_paper(&s->model);
	s->model.gamma = 2.95;
	s->method = &gb_stepper_dop853;
	s->ode = opts;
	GB_CHECK(gb_shooting_orbit(&s->model, s->method, &s->ode, x0, 300, 2, end, NULL, NULL,
				   &err) == GB_OK, "transient: %s", err.msg);
	memcpy(s->x0, end + 3, sizeof s->x0);
	s->parameter = 8;
	GB_CHECK(strcmp(gb_model_field_names[8], "gamma") == 0, "field 8 is gamma");
	s->from = 2.86;
	s->to = to;
	s->q = 1;
	s->winding = w;
	s->max_points = 200;
	s->max_q = max_q;
	s->tol = 1e-10;
}

static void print_result(const char *what, const gb_cont_result *r)
{
	int k;

	printf("%s: %d branches, %d bifurcations, %lu flow evaluations, %.2f s\n", what,
	       r->nbranch, r->nbif, r->maps, r->wall_s);
	for (k = 0; k < r->nbranch; k++)
		printf("  branch %d: %dT, winding %ld, %d points, gamma %.5f .. %.5f, ends %s / %s\n",
		       k, r->br[k].q, r->br[k].winding, r->br[k].n, r->br[k].pt[0].p,
		       r->br[k].pt[r->br[k].n - 1].p, gb_cont_end_name(r->br[k].end[0]),
		       gb_cont_end_name(r->br[k].end[1]));
	for (k = 0; k < r->nbif; k++)
		printf("  %-15s on branch %d at gamma %.8f, multiplier %.12f%+.1ei (%d secant "
		       "steps), switched to %d\n", gb_cont_bif_name(r->bif[k].type),
		       r->bif[k].branch, r->bif[k].at.p, r->bif[k].mult[0], r->bif[k].mult[1],
		       r->bif[k].iterations, r->bif[k].child);
}

/* The first bifurcation of a type on branch b, or NULL. */
static const gb_cont_bif *find(const gb_cont_result *r, int type, int b)
{
	int k;

	for (k = 0; k < r->nbif; k++)
		if (r->bif[k].type == type && r->bif[k].branch == b)
			return &r->bif[k];
	return NULL;
}

static int count(const gb_cont_result *r, int type, int b)
{
	int k, n = 0;

	for (k = 0; k < r->nbif; k++)
		n += r->bif[k].type == type && r->bif[k].branch == b;
	return n;
}

/* The period the section run finds at gamma from x0, after transient periods. */
static int section_period(double gamma, const double x0[3], long transient, double *last)
{
	gb_section_spec s;
	gb_section_result r;
	gb_error err = {0};
	int period;

	memset(&s, 0, sizeof s);
	gb_model_init_paper(&s.model);
	s.model.gamma = gamma;
	memcpy(s.initial, x0, sizeof s.initial);
	s.transient_periods = transient;
	s.sample_periods = 16;
	s.method = &gb_stepper_dop853;
	s.ode = opts;
	GB_CHECK(gb_section_run(&s, NULL, NULL, &r, &err) == GB_OK, "section: %s", err.msg);
	period = r.period;
	if (last != NULL && r.x != NULL)
		memcpy(last, r.x, 6 * sizeof(double));
	gb_section_result_clear(&r);
	return period;
}

static void check_fold(const gb_cont_result *r, double want)
{
	const gb_cont_bif *f = find(r, GB_CONT_FOLD, 0);
	const gb_cont_branch *b = &r->br[0];

	GB_CHECK(count(r, GB_CONT_FOLD, 0) == 1 && f != NULL, "one fold on the first branch");
	if (f == NULL)
		return;
	GB_CHECK_ABS(f->mult[0], 1.0, 1e-6, "fold: re mu against +1");
	GB_CHECK_ABS(f->mult[1], 0.0, 1e-6, "fold: im mu");
	GB_CHECK_ABS(f->at.p, want, 1.5e-3, "fold gamma against the scan's end of the branch");
	GB_CHECK(f->between >= 0 && f->between + 1 < b->n, "fold inside the branch");
	if (f->between < 0 || f->between + 1 >= b->n)
		return;
	GB_CHECK(b->pt[f->between].tan[3] * b->pt[f->between + 1].tan[3] < 0,
		 "the branch turns in gamma at the fold");
	GB_CHECK(f->at.p <= b->pt[f->between].p && f->at.p <= b->pt[f->between + 1].p,
		 "the fold is the branch's smallest gamma there");
	GB_CHECK(b->pt[f->between].stable != b->pt[f->between + 1].stable &&
		 fmax(b->pt[f->between].mult[0][0], b->pt[f->between + 1].mult[0][0]) > 1,
		 "stable on one side of the fold, a multiplier above 1 on the other");
}

static const gb_cont_bif *check_pd(const gb_cont_result *r, int b, double want,
				   const char *what)
{
	const gb_cont_bif *f = find(r, GB_CONT_PERIOD_DOUBLING, b);

	GB_CHECK(f != NULL, "%s: a period doubling", what);
	if (f == NULL)
		return NULL;
	GB_CHECK_ABS(f->mult[0], -1.0, 1e-6, "%s: re mu against -1", what);
	GB_CHECK_ABS(f->mult[1], 0.0, 1e-6, "%s: im mu", what);
	GB_CHECK_ABS(f->at.p, want, 1.5e-3, "%s: gamma against the scan", what);
	GB_CHECK(f->located, "%s: located", what);
	return f;
}

static void test_plus(void)
{
	static const double x0[3] = { -2, -3, -3 };
	gb_cont_spec s;
	gb_cont_result r;
	gb_error err = {0};
	const gb_cont_bif *pd, *pd2;
	int k, found = 0;

	spec_init(&s, x0, 1, 3.08, 4);
	GB_CHECK(gb_cont_run(&s, NULL, NULL, &r, &err) == GB_OK, "R+: %s", err.msg);
	print_result("R+ over [2.86, 3.08]", &r);
	GB_CHECK(r.br[0].end[0] == GB_CONT_END_BOUND && r.br[0].end[1] == GB_CONT_END_BOUND,
		 "the first branch runs from bound to bound");
	GB_CHECK(r.br[0].pt[0].p == 3.08 && r.br[0].pt[r.br[0].n - 1].p == 3.08,
		 "both ends at gamma = 3.08 (through the fold and back)");
	check_fold(&r, 2.865);
	pd = check_pd(&r, 0, 3.054, "R+ 1T");
	if (pd != NULL) {
		double xl[6];
		int pb = section_period(pd->at.p - 2e-3, pd->at.x, 400, NULL);
		int pa = section_period(pd->at.p + 2e-3, pd->at.x, 400, xl);

		printf("R+: section runs at the period doubling -/+ 2e-3: period %d / %d\n", pb, pa);
		GB_CHECK(pb == 1 && pa == 2, "period 1 below, 2 above (%d, %d)", pb, pa);
		GB_CHECK(pd->child == 1, "switched onto branch 1");
	}
	GB_CHECK(r.nbranch >= 3 && r.br[1].q == 2 && r.br[1].winding == 2 && pd != NULL &&
		 r.br[1].parent == (int)(pd - r.bif),
		 "the 2T branch (winding 2) from the first bifurcation");
	if (r.nbranch < 3 || pd == NULL)
		goto out;
	GB_CHECK(r.br[1].end[0] == GB_CONT_END_START && r.br[1].pt[0].p == pd->at.p,
		 "the 2T branch starts at the period doubling");
	for (k = 1; k < r.br[1].n && !found; k++) {
		const gb_cont_point *pt = &r.br[1].pt[k];
		double last[6], d = 0;
		int i;

		if (!pt->stable || hypot(pt->mult[0][0], pt->mult[0][1]) > 0.6)
			continue;
		found = 1;
		GB_CHECK(section_period(pt->p, pt->x, 200, last) == 2, "2T point: period 2");
		for (i = 0; i < 3; i++)
			d = fmax(d, fabs(i == 1 ? remainder(last[i] - pt->x[i], 2 * M_PI)
						: last[i] - pt->x[i]));
		printf("R+ 2T point at gamma %.6f (mu1 %.4f): section run returns to %.2e\n",
		       pt->p, pt->mult[0][0], d);
		GB_CHECK(d <= 1e-7, "the 2T branch point is the attractor (%.3g > 1e-7)", d);
	}
	GB_CHECK(found, "a stable 2T point with |mu| <= 0.6");
	pd2 = check_pd(&r, 1, 3.064, "R+ 2T");
	GB_CHECK(pd2 != NULL && pd2->child == 2 && r.br[2].q == 4, "the 4T branch");
	GB_CHECK(find(&r, GB_CONT_PERIOD_DOUBLING, 2) != NULL &&
		 fabs(find(&r, GB_CONT_PERIOD_DOUBLING, 2)->at.p - 3.066) <= 1.5e-3,
		 "the 4T branch doubles again near the scan's 8T at 3.066");
out:
	gb_cont_result_clear(&r);
}

static void test_minus(void)
{
	static const double x0[3] = { 1, 3, 0 };
	gb_cont_spec s;
	gb_cont_result r;
	gb_shooting_spec ss;
	gb_shooting_result sr;
	gb_error err = {0};
	const gb_cont_branch *b;
	const gb_cont_bif *f;
	int k, i, seen = 0;

	spec_init(&s, x0, -1, 3.10, 2);
	GB_CHECK(gb_cont_run(&s, NULL, NULL, &r, &err) == GB_OK, "R-: %s", err.msg);
	print_result("R- over [2.86, 3.10]", &r);
	check_fold(&r, 2.896);
	check_pd(&r, 0, 3.084, "R- 1T");
	GB_CHECK(r.nbranch == 2 && r.br[1].q == 2, "max_period 2: one switched branch");
	if (r.nbranch == 2) {
		f = check_pd(&r, 1, 3.095, "R- 2T");
		GB_CHECK(f != NULL && f->child == -1, "no 4T branch beyond max_period");
	}
	/* The saddle at 2.9 on the unstable side of the fold. */
	b = &r.br[0];
	f = find(&r, GB_CONT_FOLD, 0);
	for (k = 0; f != NULL && k + 1 < b->n && !seen; k++) {
		const gb_cont_point *p0 = &b->pt[k], *p1 = &b->pt[k + 1];
		double a;

		if ((p0->p - 2.9) * (p1->p - 2.9) > 0 || p0->stable || p1->stable)
			continue;
		seen = 1;
		a = (2.9 - p0->p) / (p1->p - p0->p);
		memset(&ss, 0, sizeof ss);
		ss.model = s.model;
		ss.model.gamma = 2.9;
		for (i = 0; i < 3; i++)
			ss.guess[i] = p0->x[i] + a * (p1->x[i] - p0->x[i]);
		ss.q = 1;
		ss.winding_given = 1;
		ss.winding = -1;
		ss.tol = 1e-10;
		ss.max_iter = 50;
		ss.method = &gb_stepper_dop853;
		ss.ode = opts;
		GB_CHECK(gb_shooting_run(&ss, NULL, NULL, &sr, &err) == GB_OK, "saddle: %s", err.msg);
		printf("R- saddle at 2.9: mu1 %.7f, %.2e from the branch's interpolation\n",
		       sr.mult[0][0], fmax(fabs(sr.section[0] - ss.guess[0]),
					   fmax(fabs(remainder(sr.section[1] - ss.guess[1], 2 * M_PI)),
						fabs(sr.section[2] - ss.guess[2]))));
		GB_CHECK_ABS(sr.mult[0][0], 2.148033, 1e-5, "saddle multiplier (test_shooting)");
		for (i = 0; i < 3; i++)
			GB_CHECK_ABS(i == 1 ? remainder(sr.section[i] - ss.guess[i], 2 * M_PI) :
				     sr.section[i] - ss.guess[i], 0.0, 1e-2, "saddle state %d "
				     "(chord of one step)", i);
		gb_shooting_result_clear(&sr);
	}
	GB_CHECK(seen, "the unstable side crosses gamma = 2.9");
	gb_cont_result_clear(&r);
}

static void test_bad(void)
{
	static const double x0[3] = { 1, 3, 0 };
	static const struct { const char *field; } want[] = {
		{ "continuation/to" }, { "continuation/from" }, { "continuation/max_points" },
		{ "q" },
	};
	gb_cont_spec s;
	gb_cont_result r;
	int k;

	for (k = 0; k < 4; k++) {
		gb_error err = {0};

		memset(&s, 0, sizeof s);
		gb_model_init_paper(&s.model);
		s.model.gamma = 2.95;
		memcpy(s.x0, x0, sizeof s.x0);
		s.parameter = 8;
		s.from = k == 0 ? 3.0 : 2.86;
		s.to = k == 0 ? 2.9 : k == 1 ? 2.9 : 3.08;
		s.q = k == 3 ? 0 : 1;
		s.max_points = k == 2 ? 1 : 10;
		s.tol = 1e-10;
		s.method = &gb_stepper_dop853;
		s.ode = opts;
		GB_CHECK(gb_cont_run(&s, NULL, NULL, &r, &err) == GB_EINVAL &&
			 strcmp(err.field, want[k].field) == 0, "bad spec %d: want %s, got %s", k,
			 want[k].field, err.field);
		gb_cont_result_clear(&r);
	}
}

/* ---- checkpoints: a run resumed from a snapshot ends as the uninterrupted one ----- */

typedef struct snap_copy {
	gb_cont_snap snap;              /* pointers into the copies below */
	gb_cont_result res;             /* deep copy */
	gb_cont_point *buf, *dn;
	int taken;                      /* 1 once copied */
} snap_copy;

typedef struct snap_catch {
	int calls[3];                   /* save calls seen per stage */
	int at;                         /* copy the at-th call of each stage */
	snap_copy copy[3];              /* by stage */
} snap_catch;

static void snap_copy_clear(snap_copy *c)
{
	gb_cont_result_clear(&c->res);
	free(c->buf);
	free(c->dn);
	memset(c, 0, sizeof *c);
}

static void catch_save(const gb_cont_snap *snap, void *ctx)
{
	snap_catch *k = ctx;
	snap_copy *c = &k->copy[snap->stage];
	int b, last = snap->res->nbranch - 1;

	if (++k->calls[snap->stage] != k->at || c->taken)
		return;
	c->snap = *snap;
	c->res = *snap->res;
	for (b = 0; b < GB_CONT_BRANCH_MAX; b++) {
		int n = b < snap->res->nbranch ? snap->res->br[b].n : 0;

		if (snap->stage == GB_CONT_SNAP_SWITCH && b == last)
			n = snap->n + 1;
		c->res.br[b].pt = NULL;
		if (n > 0) {
			c->res.br[b].pt = malloc((size_t)n * sizeof(gb_cont_point));
			memcpy(c->res.br[b].pt, snap->res->br[b].pt, (size_t)n * sizeof(gb_cont_point));
		}
	}
	c->snap.res = &c->res;
	if (snap->stage == GB_CONT_SNAP_SWITCH) {
		c->snap.buf = c->res.br[last].pt + 1;
	} else {
		c->buf = malloc((size_t)snap->n * sizeof *c->buf);
		memcpy(c->buf, snap->buf, (size_t)snap->n * sizeof *c->buf);
		c->snap.buf = c->buf;
	}
	if (snap->dn != NULL) {
		c->dn = malloc((size_t)snap->nd * sizeof *c->dn);
		memcpy(c->dn, snap->dn, (size_t)snap->nd * sizeof *c->dn);
		c->snap.dn = c->dn;
	}
	c->taken = 1;
}

static int same_point(const gb_cont_point *a, const gb_cont_point *b)
{
	return memcmp(&a->p, &b->p, sizeof a->p) == 0 && memcmp(a->x, b->x, sizeof a->x) == 0 &&
	       memcmp(a->mult, b->mult, sizeof a->mult) == 0 && a->stable == b->stable &&
	       memcmp(&a->s, &b->s, sizeof a->s) == 0 && memcmp(a->tan, b->tan, sizeof a->tan) == 0 &&
	       memcmp(a->monodromy, b->monodromy, sizeof a->monodromy) == 0 &&
	       memcmp(&a->det_minus, &b->det_minus, sizeof(double)) == 0 &&
	       memcmp(&a->det_plus, &b->det_plus, sizeof(double)) == 0 &&
	       a->iterations == b->iterations && memcmp(&a->tail, &b->tail, sizeof(double)) == 0;
}

/* Every bit of two results but the wall time; "" or what differs. */
static const char *same_result(const gb_cont_result *a, const gb_cont_result *b)
{
	int k, i;

	if (a->nbranch != b->nbranch || a->nbif != b->nbif || a->dropped != b->dropped)
		return "counts";
	if (a->maps != b->maps || a->stats.nfe != b->stats.nfe ||
	    a->stats.accepted != b->stats.accepted || a->stats.rejected != b->stats.rejected ||
	    memcmp(&a->stats.err_sum, &b->stats.err_sum, sizeof(double)) != 0 ||
	    memcmp(&a->stats.h_min, &b->stats.h_min, sizeof(double)) != 0)
		return "cost counters";
	for (k = 0; k < a->nbranch; k++) {
		const gb_cont_branch *x = &a->br[k], *y = &b->br[k];

		if (x->q != y->q || x->winding != y->winding || x->parent != y->parent ||
		    x->n != y->n || x->end[0] != y->end[0] || x->end[1] != y->end[1])
			return "branch fields";
		for (i = 0; i < x->n; i++)
			if (!same_point(&x->pt[i], &y->pt[i]))
				return "branch points";
	}
	for (k = 0; k < a->nbif; k++) {
		const gb_cont_bif *x = &a->bif[k], *y = &b->bif[k];

		if (x->type != y->type || x->branch != y->branch || x->between != y->between ||
		    !same_point(&x->at, &y->at) || memcmp(x->mult, y->mult, sizeof x->mult) != 0 ||
		    memcmp(x->vec, y->vec, sizeof x->vec) != 0 || x->child != y->child ||
		    x->iterations != y->iterations || x->located != y->located)
			return "bifurcations";
	}
	return "";
}

/*
 * R- from (1, 3, 0) over [2.86, 3.10], switching to 2T (two branches, a fold and period
 * doublings): one uninterrupted run whose save hook copies its state at the 4th step of
 * the lower side, of the upper side and of the switched branch; a run resumed from each
 * copy gives every bit of the uninterrupted result (the points, bifurcations and cost
 * counters; not the wall time), with fewer flows of its own; a snapshot that does not fit
 * the spec is refused (EINVAL at "resume").
 */
static void test_resume(void)
{
	static const double x0[3] = { 1, 3, 0 };
	snap_catch k;
	gb_cont_spec s;
	gb_cont_result r, r2;
	gb_error err = {0};
	int st;

	memset(&k, 0, sizeof k);
	k.at = 4;
	spec_init(&s, x0, -1, 3.10, 2);
	s.max_points = 60;
	s.ode.rtol = 1e-9;          /* lighter: the identity holds at any tolerance */
	s.ode.atol = 1e-11;
	s.save = catch_save;
	s.save_ctx = &k;
	GB_CHECK(gb_cont_run(&s, NULL, NULL, &r, &err) == GB_OK, "uninterrupted: %s", err.msg);
	printf("resume: %d branches, %d bifurcations, %lu flows; save calls by stage %d %d %d\n",
	       r.nbranch, r.nbif, r.maps, k.calls[0], k.calls[1], k.calls[2]);
	s.save = NULL;
	for (st = 0; st < 3; st++) {
		GB_CHECK(k.copy[st].taken, "a snapshot of stage %d was taken", st);
		if (!k.copy[st].taken)
			continue;
		s.resume = &k.copy[st].snap;
		memset(&err, 0, sizeof err);
		GB_CHECK(gb_cont_run(&s, NULL, NULL, &r2, &err) == GB_OK, "resumed at stage %d: %s",
			 st, err.msg);
		GB_CHECK(strcmp(same_result(&r, &r2), "") == 0, "resumed at stage %d: same result "
			 "(%s differ)", st, same_result(&r, &r2));
		GB_CHECK(k.copy[st].res.maps > 0 && k.copy[st].res.maps < r.maps,
			 "stage %d: the snapshot had made %lu of the %lu flows", st,
			 k.copy[st].res.maps, r.maps);
		gb_cont_result_clear(&r2);
	}
	/* a snapshot of the switched branch on a spec without switching: refused */
	s.max_points = 3;
	s.resume = &k.copy[2].snap;
	memset(&err, 0, sizeof err);
	GB_CHECK(gb_cont_run(&s, NULL, NULL, &r2, &err) == GB_EINVAL &&
		 strcmp(err.field, "resume") == 0, "a snapshot that does not fit: EINVAL at "
		 "resume, got %s", err.field);
	gb_cont_result_clear(&r2);
	for (st = 0; st < 3; st++)
		snap_copy_clear(&k.copy[st]);
	gb_cont_result_clear(&r);
}

int main(void)
{
	test_resume();
	test_bad();
	test_plus();
	test_minus();
	return gb_test_done();
}
