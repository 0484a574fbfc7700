/*
 * continuation.c: pseudo-arclength continuation of periodic orbits on the shooting
 * equations, with fold and period-doubling location and branch switching (see
 * continuation.h for the method and its constants).
 *
 * Cost: one evaluation of the augmented system is one integration of the variational
 * equations over q T plus two of the state alone (the difference quotient in p); a
 * corrector takes 2 to 4 of them, a location about 5 correctors.
 */
#include "core/continuation.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <gsl/gsl_linalg.h>
#include <gsl/gsl_matrix.h>

#include "core/shooting.h"

#define CN_NEWTON_MAX 8        /* corrector iterations */
#define CN_DY_MAX 1.0          /* a larger Newton step is a failed corrector */
#define CN_DS_MIN 1e-7         /* smallest arclength step */
#define CN_COS_MAX 0.906       /* cos 25 degrees: the largest turn of the tangent */
#define CN_LOC_MAX 40          /* secant steps of a location */
#define CN_MU_TOL 1e-10        /* a located multiplier's distance to +-1 */

typedef struct cn_ctx {
	const gb_cont_spec *s;     /* the spec */
	gb_model m;                /* working copy of the model */
	double *pp;                /* the continued field of m */
	gb_cont_result *res;       /* being filled */
	gb_progress_fn progress;   /* may be NULL */
	void *pctx;                /* its context */
	long done;                 /* points made (progress) */
	int stopped;               /* progress asked to stop: every evaluation fails */
	long budget;               /* points that max_points allows, roughly */
	double dp_max;             /* largest |dp| per step */
	int stage;                 /* GB_CONT_SNAP_*: where the run is (checkpoints) */
	int bif_k;                 /* SWITCH: at which bifurcation */
	gb_cont_point *dn;         /* UP: the finished lower side ... */
	int nd, ed;                /* ... its points and end */
	int b1;                    /* UP: the bifurcations found on the lower side */
} cn_ctx;

static double cn_now(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double cn_det3(const double a[9])
{
	return a[0] * (a[4] * a[8] - a[5] * a[7]) - a[1] * (a[3] * a[8] - a[5] * a[6]) +
	       a[2] * (a[3] * a[7] - a[4] * a[6]);
}

static double cn_dot4(const double a[4], const double b[4])
{
	return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
}

static double cn_norm4(const double a[4])
{
	return sqrt(cn_dot4(a, a));
}

static void cn_y(const gb_cont_point *pt, double y[4])
{
	y[0] = pt->x[0];
	y[1] = pt->x[1];
	y[2] = pt->x[2];
	y[3] = pt->p;
}

/*
 * F and J = [Phi - I | dF/dp] (3 x 4, row-major) at y, with the q section states and
 * Phi. Returns GB_OK or the integration's failure (err filled).
 */
static int cn_cancelled(cn_ctx *c);

/* The progress function of the integrations: the continuation's check (f unused). */
static int cn_check_fn(double f, void *ctx)
{
	(void)f;
	return cn_cancelled(ctx);
}

static gb_status cn_eval(cn_ctx *c, int q, long w, const double y[4], double F[3],
			 double J[12], double *sec, double phi[9], gb_error *err)
{
	double xe[3], xp[6], xm[6], h = 1e-5 * fmax(1.0, fabs(y[3]));
	gb_progress_fn chk = c->progress != NULL ? cn_check_fn : NULL;
	gb_status rc;
	int i, k;

	if (c->stopped)
		return GB_ECANCELED;
	*c->pp = y[3];
	rc = gb_shooting_map_torque(&c->m, &c->s->torque, c->s->method, &c->s->ode, 0.0, y,
				    q, sec, xe, phi, &c->res->stats, chk, c, err);
	if (rc == GB_OK) {
		*c->pp = y[3] + h;
		rc = gb_shooting_orbit_torque(&c->m, &c->s->torque, c->s->method, &c->s->ode, y,
					      q, 2, xp, chk, c, err);
	}
	if (rc == GB_OK) {
		*c->pp = y[3] - h;
		rc = gb_shooting_orbit_torque(&c->m, &c->s->torque, c->s->method, &c->s->ode, y,
					      q, 2, xm, chk, c, err);
	}
	*c->pp = y[3];
	c->res->maps += 3;
	if (rc != GB_OK)
		return rc;
	F[0] = xe[0] - y[0];
	F[1] = xe[1] - y[1] - 2 * M_PI * (double)w;
	F[2] = xe[2] - y[2];
	for (i = 0; i < 3; i++) {
		for (k = 0; k < 3; k++)
			J[4 * i + k] = phi[3 * i + k] - (i == k ? 1.0 : 0.0);
		J[4 * i + 3] = (xp[3 + i] - xm[3 + i]) / (2 * h);
	}
	for (i = 0; i < 12; i++)
		if (!isfinite(J[i]) || (i < 3 && !isfinite(F[i])))
			return gb_error_set(err, GB_ENONFINITE, "", "non-finite Jacobian");
	return GB_OK;
}

/* Solve [J; cv] out = rhs (4 x 4, LU with partial pivoting); 0, or -1 when singular. */
static int cn_solve4(const double J[12], const double cv[4], const double rhs[4],
		     double out[4])
{
	double a[16], b[4];
	gsl_matrix_view A = gsl_matrix_view_array(a, 4, 4);
	gsl_vector_view B = gsl_vector_view_array(b, 4);
	gsl_vector_view X = gsl_vector_view_array(out, 4);
	gsl_permutation *perm = gsl_permutation_alloc(4);
	int i, sgn, bad = 0;

	if (perm == NULL)
		return -1;
	memcpy(a, J, 12 * sizeof(double));
	memcpy(a + 12, cv, 4 * sizeof(double));
	memcpy(b, rhs, sizeof b);
	if (gsl_linalg_LU_decomp(&A.matrix, perm, &sgn) != 0 ||
	    fabs(gsl_linalg_LU_det(&A.matrix, sgn)) < 1e-300 ||
	    gsl_linalg_LU_solve(&A.matrix, perm, &B.vector, &X.vector) != 0)
		bad = 1;
	for (i = 0; !bad && i < 4; i++)
		if (!isfinite(out[i]))
			bad = 1;
	gsl_permutation_free(perm);
	return bad ? -1 : 0;
}

/* The unit tangent t with J t = 0 and prev . t > 0: [J; prev] t = e_4. */
static int cn_tangent(const double J[12], const double prev[4], double t[4])
{
	static const double e4[4] = { 0, 0, 0, 1 };
	double n;
	int i;

	if (cn_solve4(J, prev, e4, t) != 0)
		return -1;
	n = cn_norm4(t);
	if (!(n > 0) || !isfinite(n))
		return -1;
	for (i = 0; i < 4; i++)
		t[i] /= n;
	return 0;
}

/* The null vector of a 3 x 4 matrix of rank 3: its signed 3 x 3 minors, normalised. */
static int cn_minors(const double J[12], double t[4])
{
	double n;
	int i, r, k;

	for (i = 0; i < 4; i++) {
		double a[9];

		for (r = 0; r < 3; r++) {
			int col = 0;

			for (k = 0; k < 4; k++)
				if (k != i)
					a[3 * r + col++] = J[4 * r + k];
		}
		t[i] = (i % 2 ? -1.0 : 1.0) * cn_det3(a);
	}
	n = cn_norm4(t);
	if (!(n > 0) || !isfinite(n))
		return -1;
	for (i = 0; i < 4; i++)
		t[i] /= n;
	return 0;
}

/* The point's fields from an evaluation at y. */
static gb_status cn_fill(int q, const double y[4], const double *sec, const double phi[9],
			 gb_cont_point *pt)
{
	double a[9];
	int i;

	pt->tail = 0;
	memset(pt->x, 0, sizeof pt->x);
	memcpy(pt->x, sec, 3 * (size_t)q * sizeof(double));
	memcpy(pt->x, y, 3 * sizeof(double));
	pt->p = y[3];
	memcpy(pt->monodromy, phi, sizeof pt->monodromy);
	if (gb_shooting_eigen3(phi, pt->mult) != GB_OK)
		return GB_ENOCONV;
	pt->stable = 1;
	for (i = 0; i < 3; i++)
		if (!(hypot(pt->mult[i][0], pt->mult[i][1]) < 1))
			pt->stable = 0;
	for (i = 0; i < 9; i++)
		a[i] = phi[i] - (i % 4 == 0 ? 1.0 : 0.0);
	pt->det_minus = cn_det3(a);
	for (i = 0; i < 9; i++)
		a[i] = phi[i] + (i % 4 == 0 ? 1.0 : 0.0);
	pt->det_plus = cn_det3(a);
	return GB_OK;
}

/*
 * Newton on F = 0, cv . (y - yp) = 0 from yp into pt (its tangent left alone), with
 * the Jacobian at the returned point in J. GB_OK, GB_ENOCONV (no convergence, a
 * singular matrix or an integration failure), GB_ENOMEM.
 */
static gb_status cn_correct(cn_ctx *c, int q, long w, const double yp[4], const double cv[4],
			    gb_cont_point *pt, double J[12])
{
	double y[4], F[3], sec[3 * GB_CONT_Q_MAX], phi[9], r[4], dy[4], step = INFINITY;
	gb_error e = {0};
	gb_status rc;
	int it, i;

	memcpy(y, yp, sizeof y);
	for (it = 0;; it++) {
		rc = cn_eval(c, q, w, y, F, J, sec, phi, &e);
		if (rc == GB_ENOMEM)
			return rc;
		if (rc != GB_OK)
			return GB_ENOCONV;
		if (it > 0 && step <= c->s->tol) {
			pt->iterations = it;
			return cn_fill(q, y, sec, phi, pt);
		}
		if (it == CN_NEWTON_MAX)
			return GB_ENOCONV;
		for (i = 0; i < 3; i++)
			r[i] = -F[i];
		r[3] = -(cn_dot4(cv, y) - cn_dot4(cv, yp));
		if (cn_solve4(J, cv, r, dy) != 0)
			return GB_ENOCONV;
		step = 0;
		for (i = 0; i < 4; i++) {
			step = fmax(step, fabs(dy[i]));
			y[i] += dy[i];
		}
		if (step > CN_DY_MAX)
			return GB_ENOCONV;
	}
}

/* The eigenvalue of pt nearest to target (+-1), its index. */
static int cn_nearest(const gb_cont_point *pt, double target)
{
	int i, best = 0;

	for (i = 1; i < 3; i++)
		if (hypot(pt->mult[i][0] - target, pt->mult[i][1]) <
		    hypot(pt->mult[best][0] - target, pt->mult[best][1]))
			best = i;
	return best;
}

/* The test function of kind 0 (det(Phi + I)), 1 (det(Phi - I)), 2 (the tangent's dp). */
static double cn_g(const gb_cont_point *pt, int kind)
{
	return kind == 0 ? pt->det_plus : kind == 1 ? pt->det_minus : pt->tan[3];
}

/* Is pt's crossing multiplier close enough to the target of kind? */
static int cn_located(const gb_cont_point *pt, int kind)
{
	double target = kind == 0 ? -1.0 : 1.0;
	int k = cn_nearest(pt, target);

	if (kind == 2)
		return fabs(pt->tan[3]) <= 1e-12;
	return hypot(pt->mult[k][0] - target, pt->mult[k][1]) <= CN_MU_TOL;
}

/*
 * The zero of the test function between a and b (b corrected on the hyperplane
 * a.tan . (y - ya) = sb): Illinois on sigma in (0, sb), each trial point corrected on
 * its hyperplane. out gets the last trial point (or the nearer end when the first
 * trial fails); *iters the trials.
 */
static gb_status cn_locate(cn_ctx *c, int q, long w, const gb_cont_point *a,
			   const gb_cont_point *b, double sb, int kind, gb_cont_point *out,
			   int *iters)
{
	double s0 = 0, g0 = cn_g(a, kind), s1 = sb, g1 = cn_g(b, kind), ya[4], J[12];
	gb_cont_point pm;
	gb_status rc;
	int k, i;

	*out = fabs(g0) < fabs(g1) ? *a : *b;
	*iters = 0;
	cn_y(a, ya);
	for (k = 0; k < CN_LOC_MAX; k++) {
		double s2 = s1 - g1 * (s1 - s0) / (g1 - g0), yp[4], lo = fmin(s0, s1),
		       hi = fmax(s0, s1), g2;

		if (!(s2 > lo && s2 < hi))
			s2 = 0.5 * (lo + hi);
		for (i = 0; i < 4; i++)
			yp[i] = ya[i] + s2 * a->tan[i];
		rc = cn_correct(c, q, w, yp, a->tan, &pm, J);
		if (rc == GB_ENOMEM)
			return rc;
		if (rc != GB_OK || cn_tangent(J, a->tan, pm.tan) != 0)
			break;
		*out = pm;
		*iters = k + 1;
		g2 = cn_g(&pm, kind);
		if (cn_located(&pm, kind) || hi - lo <= 1e-13 || g2 == 0)
			break;
		if (g2 * g1 < 0) {
			s0 = s1;
			g0 = g1;
		} else {
			g0 *= 0.5;
		}
		s1 = s2;
		g1 = g2;
	}
	return GB_OK;
}

/* Find and locate the bifurcations between consecutive points a, b of branch bi. */
static gb_status cn_detect(cn_ctx *c, int bi, const gb_cont_point *a, const gb_cont_point *b,
			   int between)
{
	const gb_cont_branch *br = &c->res->br[bi];
	double ya[4], yb[4], d[4], sb;
	int turn = a->tan[3] * b->tan[3] < 0, cross[2], kind;

	cross[0] = (a->det_plus < 0) != (b->det_plus < 0);
	cross[1] = (a->det_minus < 0) != (b->det_minus < 0) || turn;
	cn_y(a, ya);
	cn_y(b, yb);
	for (kind = 0; kind < 4; kind++)
		d[kind] = yb[kind] - ya[kind];
	sb = cn_dot4(a->tan, d);
	for (kind = 0; kind < 2; kind++) {
		gb_cont_bif *f;
		gb_status rc;
		double target = kind == 0 ? -1.0 : 1.0;
		int m, lk = kind;

		if (!cross[kind])
			continue;
		if (c->res->nbif == GB_CONT_BIF_MAX) {
			c->res->dropped++;
			continue;
		}
		f = &c->res->bif[c->res->nbif];
		memset(f, 0, sizeof *f);
		if (kind == 1 && (a->det_minus < 0) == (b->det_minus < 0))
			lk = 2;     /* a turn without a sign change of det: locate dp = 0 */
		rc = cn_locate(c, br->q, br->winding, a, b, sb, lk, &f->at, &f->iterations);
		if (rc != GB_OK)
			return rc;
		f->type = kind == 0 ? GB_CONT_PERIOD_DOUBLING
				    : turn ? GB_CONT_FOLD : GB_CONT_BRANCH_POINT;
		f->branch = bi;
		f->between = between;
		f->child = -1;
		m = cn_nearest(&f->at, target);
		f->mult[0] = f->at.mult[m][0];
		f->mult[1] = f->at.mult[m][1];
		gb_shooting_nullvec(f->at.monodromy, f->mult[0], f->vec);
		f->located = hypot(f->mult[0] - target, f->mult[1]) <= 1e-6;
		f->at.s = a->s + (b->s - a->s) * (sb != 0 ? cn_dot4(a->tan, (double[4]){
				f->at.x[0] - ya[0], f->at.x[1] - ya[1], f->at.x[2] - ya[2],
				f->at.p - ya[3] }) / sb : 0);
		c->res->nbif++;
	}
	return GB_OK;
}

/* Max-norm distance of a 2 m T orbit's state after m T to its start, less the half turn. */
static double cn_half(const gb_cont_point *pt, int q, long w)
{
	double d = 0;
	int i;

	for (i = 0; i < 3; i++)
		d = fmax(d, fabs(pt->x[3 * (q / 2) + i] - pt->x[i] -
				 (i == 1 ? M_PI * (double)w : 0)));
	return d;
}

/* Once progress asked to stop, every later call says so (c->stopped). */
static int cn_cancelled(cn_ctx *c)
{
	double f = c->budget > 0 ? (double)c->done / (double)c->budget : 0;

	if (!c->stopped && c->progress != NULL && c->progress(fmin(f, 0.99), c->pctx) != 0)
		c->stopped = 1;
	return c->stopped;
}

/*
 * Follow branch bi from buf[0] (converged, with its tangent) into buf[1..cap-1];
 * bifurcations between buf[i] and buf[i + 1] get between = i + offset. *n the points
 * (with buf[0]), *end why it stopped. sgn: the sign of the arclength stored.
 */
static gb_status cn_follow(cn_ctx *c, int bi, gb_cont_point *buf, int cap, int offset,
			   double sgn, const gb_cont_snap *rs, int *n, int *end)
{
	const gb_cont_branch *br = &c->res->br[bi];
	const gb_cont_spec *s = c->s;
	double ds_max = s->ds_max > 0 ? s->ds_max : GB_CONT_DS_MAX_DEFAULT, ds = fmin(0.01, ds_max), J[12],
	       half_max = 0;
	gb_status rc;
	int i;

	*n = 1;
	if (rs != NULL) {          /* buf[0 .. rs->n - 1] are the resumed points */
		*n = rs->n;
		ds = rs->ds;
		half_max = rs->half_max;
	}
	for (;;) {
		gb_cont_point *cur = &buf[*n - 1], nw;
		double yc[4], yp[4], yn[4], chord = 0;
		int ok, beyond;

		if (s->save != NULL) {
			gb_cont_snap snap = { .stage = c->stage, .bif_k = c->bif_k, .n = *n,
					      .buf = buf, .ds = ds, .half_max = half_max,
					      .done = c->done, .budget = c->budget,
					      .nd = c->nd, .ed = c->ed, .b1 = c->b1,
					      .dn = c->stage == GB_CONT_SNAP_UP ? c->dn : NULL,
					      .res = c->res };

			s->save(&snap, s->save_ctx);
		}
		if (*n >= cap) {
			*end = GB_CONT_END_POINTS;
			return GB_OK;
		}
		if (cn_cancelled(c))
			return GB_ECANCELED;
		cn_y(cur, yc);
		for (i = 0; i < 4; i++)
			yp[i] = yc[i] + ds * cur->tan[i];
		rc = cn_correct(c, br->q, br->winding, yp, cur->tan, &nw, J);
		if (rc == GB_ENOMEM)
			return rc;
		ok = rc == GB_OK && cn_tangent(J, cur->tan, nw.tan) == 0 &&
		     cn_dot4(nw.tan, cur->tan) >= CN_COS_MAX && fabs(nw.p - cur->p) <= c->dp_max;
		if (!ok) {
			ds *= 0.5;
			if (ds < CN_DS_MIN) {
				*end = GB_CONT_END_STEP;
				return GB_OK;
			}
			continue;
		}
		beyond = nw.p < s->from || nw.p > s->to;
		if (beyond) {
			/* Put the last point on the bound: natural parameter there. */
			static const double ep[4] = { 0, 0, 0, 1 };
			double bnd = nw.p > s->to ? s->to : s->from, fr = (bnd - cur->p) / (nw.p - cur->p);
			gb_cont_point nb;

			cn_y(&nw, yn);
			for (i = 0; i < 4; i++)
				yp[i] = yc[i] + fr * (yn[i] - yc[i]);
			yp[3] = bnd;
			rc = cn_correct(c, br->q, br->winding, yp, ep, &nb, J);
			if (rc == GB_ENOMEM)
				return rc;
			if (rc == GB_OK && cn_tangent(J, cur->tan, nb.tan) == 0)
				nw = nb;
		}
		cn_y(&nw, yn);
		for (i = 0; i < 4; i++)
			chord += (yn[i] - yc[i]) * (yn[i] - yc[i]);
		nw.s = cur->s + sgn * sqrt(chord);
		rc = cn_detect(c, bi, cur, &nw, *n - 1 + offset);
		if (rc != GB_OK)
			return rc;
		buf[(*n)++] = nw;
		c->done++;
		if (beyond) {
			*end = GB_CONT_END_BOUND;
			return GB_OK;
		}
		if (br->parent >= 0) {
			double half = cn_half(&nw, br->q, br->winding);

			half_max = fmax(half_max, half);
			if (half_max > 1e-3 && half < 0.05 * half_max) {
				*end = GB_CONT_END_REJOIN;
				return GB_OK;
			}
		}
		if (nw.iterations <= 3)
			ds = fmin(1.5 * ds, ds_max);
		else if (nw.iterations >= 6)
			ds *= 0.6;
	}
}

/* The first branch: Newton at the start, then both ways. */
static gb_status cn_first(cn_ctx *c, const gb_cont_snap *rs, gb_error *err)
{
	static const double ep[4] = { 0, 0, 0, 1 };
	const gb_cont_spec *s = c->s;
	gb_cont_branch *br = &c->res->br[0];
	gb_cont_point *up = NULL, *dn = NULL;
	double y0[4], J[12];
	int nu = 0, nd = 0, eu = 0, ed = 0, b0, b1, k, i;
	gb_status rc;

	br->q = s->q;
	br->winding = s->winding;
	br->parent = -1;
	br->n = 0;
	br->pt = NULL;
	c->res->nbranch = 1;
	up = malloc((size_t)s->max_points * sizeof *up);
	dn = malloc((size_t)s->max_points * sizeof *dn);
	if (up == NULL || dn == NULL) {
		rc = gb_error_set(err, GB_ENOMEM, "", "out of memory");
		goto out;
	}
	if (rs != NULL) {
		/* Resumed: the sides so far, and the start point up[0] from dn[0]. */
		if (rs->stage == GB_CONT_SNAP_DOWN) {
			memcpy(dn, rs->buf, (size_t)rs->n * sizeof *dn);
		} else {
			memcpy(dn, rs->dn, (size_t)rs->nd * sizeof *dn);
			memcpy(up, rs->buf, (size_t)rs->n * sizeof *up);
			nd = rs->nd;
			ed = rs->ed;
		}
		up[0] = dn[0];
		for (i = 0; i < 4; i++)
			up[0].tan[i] = -dn[0].tan[i];
		goto sides;
	}
	memcpy(y0, s->x0, 3 * sizeof(double));
	y0[1] = remainder(y0[1], 2 * M_PI);
	y0[3] = *c->pp;
	memset(up, 0, sizeof *up);
	rc = cn_correct(c, s->q, s->winding, y0, ep, &up[0], J);
	if (rc == GB_OK && cn_minors(J, up[0].tan) != 0)
		rc = GB_ENOCONV;
	if (rc != GB_OK) {
		rc = gb_error_set(err, rc, "", "Newton at the start (%s = %.17g) did not converge "
				  "from the given state", gb_model_field_names[s->parameter], y0[3]);
		goto out;
	}
	if (up[0].tan[3] < 0)
		for (i = 0; i < 4; i++)
			up[0].tan[i] = -up[0].tan[i];
	dn[0] = up[0];
	for (i = 0; i < 4; i++)
		dn[0].tan[i] = -up[0].tan[i];
sides:
	/* The first branch starts with no bifurcation found (b0 = 0); b1 after its lower
	 * side is the count then, which a side resumed past it recorded in nbif. */
	b0 = 0;
	rc = GB_OK;
	c->stage = GB_CONT_SNAP_DOWN;
	if (rs == NULL || rs->stage == GB_CONT_SNAP_DOWN)
		rc = cn_follow(c, 0, dn, s->max_points, 0, -1.0, rs, &nd, &ed);
	b1 = rs != NULL && rs->stage == GB_CONT_SNAP_UP ? rs->b1 : c->res->nbif;
	c->stage = GB_CONT_SNAP_UP;
	c->dn = dn;
	c->nd = nd;
	c->ed = ed;
	c->b1 = b1;
	if (rc == GB_OK)
		rc = cn_follow(c, 0, up, s->max_points, 0, 1.0,
			       rs != NULL && rs->stage == GB_CONT_SNAP_UP ? rs : NULL, &nu, &eu);
	if (rc != GB_OK) {
		if (rc != GB_ECANCELED)
			gb_error_set(err, rc, "", "out of memory");
		else
			gb_error_set(err, rc, "", "cancelled");
		goto out;
	}
	/* Stitch: dn reversed (tangents turned to the branch's direction), then up. */
	br->pt = malloc((size_t)(nd + nu - 1) * sizeof *br->pt);
	if (br->pt == NULL) {
		rc = gb_error_set(err, GB_ENOMEM, "", "out of memory");
		goto out;
	}
	for (k = 0; k < nd; k++) {
		br->pt[k] = dn[nd - 1 - k];
		for (i = 0; i < 4; i++)
			br->pt[k].tan[i] = -br->pt[k].tan[i];
	}
	memcpy(br->pt + nd, up + 1, (size_t)(nu - 1) * sizeof *up);
	br->n = nd + nu - 1;
	br->end[0] = ed;
	br->end[1] = eu;
	for (k = b0; k < b1; k++)
		c->res->bif[k].between = nd - 2 - c->res->bif[k].between;
	for (k = b1; k < c->res->nbif; k++)
		c->res->bif[k].between += nd - 1;
out:
	free(up);
	free(dn);
	return rc;
}

/* Switch at period doubling bi onto a branch of twice the period, and follow it. */
static gb_status cn_switch(cn_ctx *c, int fi, const gb_cont_snap *rs, gb_error *err)
{
	static const double eps[3] = { 1e-3, 3e-3, 1e-2 };
	gb_cont_bif *f = &c->res->bif[fi];
	const gb_cont_branch *pa = &c->res->br[f->branch];
	gb_cont_branch *br;
	double ys[4], yp[4], v4[4], J[12], F[3], phi[9], sec[3 * GB_CONT_Q_MAX];
	int q = 2 * pa->q, k, i, n = 0, end = 0, found = 0;
	long w = 2 * pa->winding;
	gb_error e = {0};
	gb_status rc;

	c->stage = GB_CONT_SNAP_SWITCH;
	c->bif_k = fi;
	if (rs != NULL) {          /* resumed: the branch under way is the last one */
		br = &c->res->br[c->res->nbranch - 1];
		goto follow;
	}
	if (q > c->s->max_q)
		return GB_OK;
	if (c->res->nbranch == GB_CONT_BRANCH_MAX) {
		c->res->dropped++;
		return GB_OK;
	}
	br = &c->res->br[c->res->nbranch];
	memset(br, 0, sizeof *br);
	br->q = q;
	br->winding = w;
	br->parent = fi;
	br->pt = malloc((size_t)c->s->max_points * sizeof *br->pt);
	if (br->pt == NULL)
		return gb_error_set(err, GB_ENOMEM, "", "out of memory");
	c->res->nbranch++;
	cn_y(&f->at, ys);
	for (i = 0; i < 3; i++)
		v4[i] = f->vec[i];
	v4[3] = 0;
	rc = cn_eval(c, q, w, ys, F, J, sec, phi, &e);
	if (rc == GB_OK)
		rc = cn_fill(q, ys, sec, phi, &br->pt[0]);
	if (rc == GB_ENOMEM)
		return gb_error_set(err, rc, "", "out of memory");
	if (rc != GB_OK)
		goto none;
	memcpy(br->pt[0].tan, v4, sizeof v4);
	br->pt[0].s = 0;
	br->pt[0].iterations = 0;
	for (k = 0; k < 3 && !found; k++) {
		double dist = 0;

		for (i = 0; i < 4; i++)
			yp[i] = ys[i] + eps[k] * v4[i];
		rc = cn_correct(c, q, w, yp, v4, &br->pt[1], J);
		if (rc == GB_ENOMEM)
			return gb_error_set(err, rc, "", "out of memory");
		if (rc != GB_OK || cn_tangent(J, v4, br->pt[1].tan) != 0)
			continue;
		/* The q T orbit traversed twice closes after half the period. */
		dist = cn_half(&br->pt[1], q, w);
		found = dist > 0.1 * eps[k];
		br->pt[1].s = eps[k];
	}
	if (!found)
		goto none;
	f->child = c->res->nbranch - 1;
	br->end[0] = GB_CONT_END_START;
follow:
	rc = cn_follow(c, c->res->nbranch - 1, br->pt + 1, c->s->max_points - 1, 1, 1.0, rs, &n,
		       &end);
	br->n = n + 1;
	br->end[1] = end;
	if (rc == GB_ECANCELED)
		return gb_error_set(err, rc, "", "cancelled");
	if (rc != GB_OK)
		return gb_error_set(err, rc, "", "out of memory");
	return GB_OK;
none:
	/* No 2 q T branch found: keep the bifurcation, drop the branch. */
	free(br->pt);
	memset(br, 0, sizeof *br);
	c->res->nbranch--;
	return GB_OK;
}

static gb_status cn_check(const gb_cont_spec *s, gb_error *err)
{
	gb_status rc = gb_model_check(&s->model, err);
	gb_model m = s->model;
	double p0;

	if (rc == GB_OK)
		rc = gb_model_check_state(&s->model, s->x0, "initial", err);
	if (rc != GB_OK)
		return rc;
	if (s->parameter < 0 || s->parameter >= GB_MODEL_NFIELDS)
		return gb_error_set(err, GB_EINVAL, "continuation/parameter", "no such parameter");
	p0 = *gb_model_field(&m, s->parameter);
	if (!(s->from < s->to) || !isfinite(s->from) || !isfinite(s->to))
		return gb_error_set(err, GB_EINVAL, "continuation/to", "from < to is needed");
	if (!(p0 >= s->from && p0 <= s->to))
		return gb_error_set(err, GB_EINVAL, "continuation/from", "the start %s = %.17g is "
				    "outside [from, to] = [%.17g, %.17g]",
				    gb_model_field_names[s->parameter], p0, s->from, s->to);
	if (s->q < 1 || s->q > GB_CONT_Q_MAX)
		return gb_error_set(err, GB_EINVAL, "q", "q must be in 1..%d", GB_CONT_Q_MAX);
	if (s->max_q > GB_CONT_Q_MAX)
		return gb_error_set(err, GB_EINVAL, "continuation/max_period",
				    "max_period must be at most %d", GB_CONT_Q_MAX);
	if (s->max_points < 2 || s->max_points > GB_CONT_POINTS_MAX)
		return gb_error_set(err, GB_EINVAL, "continuation/max_points",
				    "max_points must be in 2..%d", GB_CONT_POINTS_MAX);
	if (!(s->tol > 0) || !isfinite(s->tol))
		return gb_error_set(err, GB_EINVAL, "tol", "tol must be positive");
	if (!(s->ds_max >= 0) || !isfinite(s->ds_max))
		return gb_error_set(err, GB_EINVAL, "continuation/ds_max", "ds_max must be >= 0");
	if (s->method == NULL)
		return gb_error_set(err, GB_EINVAL, "integrator", "no integration method");
	rc = gb_torque_check(&s->torque, err);
	if (rc == GB_OK)
		rc = gb_shooting_torque_fits(&s->torque, s->q * gb_model_period(&s->model), 0,
					     NULL, err);
	if (rc == GB_OK && s->torque.kind != GB_TORQUE_NONE &&
	    s->torque.kind != GB_TORQUE_CONSTANT &&
	    strcmp(gb_model_field_names[s->parameter], "eta") == 0)
		rc = gb_error_set(err, GB_EINVAL, "continuation/parameter", "a time-varying "
				  "torque fits the period only at the start's eta: continuing in "
				  "eta would move T under it");
	return rc;
}

/* Is rs a state that a run of s can have been in? (Counts and stages; the numbers are
 * the caller's, who checked the bytes they came from.) */
static int cn_snap_fits(const gb_cont_spec *s, const gb_cont_snap *rs)
{
	const gb_cont_result *r = rs->res;
	int k, last, cap;

	if (r == NULL || rs->buf == NULL || rs->stage < GB_CONT_SNAP_DOWN ||
	    rs->stage > GB_CONT_SNAP_SWITCH || r->nbranch < 1 ||
	    r->nbranch > GB_CONT_BRANCH_MAX || r->nbif < 0 || r->nbif > GB_CONT_BIF_MAX ||
	    !(rs->ds > 0) || !isfinite(rs->ds))
		return 0;
	last = r->nbranch - 1;
	for (k = 0; k < r->nbranch; k++) {
		cap = k == 0 ? 2 * s->max_points - 1 : s->max_points;
		if (r->br[k].n < 0 || r->br[k].n > cap)
			return 0;
		if ((rs->stage != GB_CONT_SNAP_SWITCH || k != last) &&
		    (r->br[k].n > 0) != (r->br[k].pt != NULL))
			return 0;
		if (k > 0 && (r->br[k].q < 1 || r->br[k].q > GB_CONT_Q_MAX))
			return 0;
	}
	if (rs->stage != GB_CONT_SNAP_SWITCH)
		return r->nbranch == 1 && r->br[0].n == 0 && rs->n >= 1 &&
		       rs->n <= s->max_points && (rs->stage == GB_CONT_SNAP_DOWN ||
		       (rs->dn != NULL && rs->nd >= 1 && rs->nd <= s->max_points &&
			rs->b1 >= 0 && rs->b1 <= r->nbif));
	return last >= 1 && r->br[last].n == 0 && r->br[last].pt != NULL && rs->n >= 1 &&
	       rs->n <= s->max_points - 1 && rs->buf == r->br[last].pt + 1 &&
	       rs->bif_k >= 0 && rs->bif_k < r->nbif &&
	       r->bif[rs->bif_k].type == GB_CONT_PERIOD_DOUBLING &&
	       r->bif[rs->bif_k].child == last;
}

/* res from the resumed state rs (its branches' points copied; a switched branch gets
 * room for max_points as cn_switch gives it). */
static gb_status cn_restore(const gb_cont_spec *s, const gb_cont_snap *rs, gb_cont_result *res)
{
	int k;

	*res = *rs->res;
	for (k = 0; k < GB_CONT_BRANCH_MAX; k++)
		res->br[k].pt = NULL;
	for (k = 0; k < rs->res->nbranch; k++) {
		const gb_cont_branch *b = &rs->res->br[k];
		int n = b->n;

		if (k > 0 && rs->stage == GB_CONT_SNAP_SWITCH && k == rs->res->nbranch - 1)
			n = rs->n + 1;      /* the one under way: pt[0] and buf */
		if (n == 0)
			continue;
		res->br[k].pt = malloc((size_t)(k > 0 ? s->max_points : n) * sizeof *b->pt);
		if (res->br[k].pt == NULL)
			return GB_ENOMEM;
		memcpy(res->br[k].pt, b->pt, (size_t)n * sizeof *b->pt);
	}
	return GB_OK;
}

gb_status gb_cont_run(const gb_cont_spec *s, gb_progress_fn progress, void *ctx,
		      gb_cont_result *res, gb_error *err)
{
	const gb_cont_snap *rs = s->resume;
	cn_ctx c;
	double t0 = cn_now();
	gb_status rc;
	int k, k0 = 0;

	memset(res, 0, sizeof *res);
	rc = cn_check(s, err);
	if (rc != GB_OK)
		return rc;
	memset(&c, 0, sizeof c);
	c.s = s;
	c.m = s->model;
	c.pp = gb_model_field(&c.m, s->parameter);
	c.res = res;
	c.progress = progress;
	c.pctx = ctx;
	c.budget = 2L * s->max_points;
	c.dp_max = (s->to - s->from) / 25;
	if (rs != NULL) {
		if (!cn_snap_fits(s, rs))
			return gb_error_set(err, GB_EINVAL, "resume", "the state to resume from "
					    "does not fit this continuation");
		if (cn_restore(s, rs, res) != GB_OK) {
			gb_cont_result_clear(res);
			return gb_error_set(err, GB_ENOMEM, "", "out of memory");
		}
		c.done = rs->done;
		c.budget = rs->budget;
	}
	if (rs == NULL || rs->stage != GB_CONT_SNAP_SWITCH) {
		rc = cn_first(&c, rs, err);
	} else {
		/* the switched branch under way, then the bifurcations after it */
		k0 = rs->bif_k + 1;
		rc = cn_switch(&c, rs->bif_k, rs, err);
	}
	for (k = k0; rc == GB_OK && k < res->nbif; k++)
		if (res->bif[k].type == GB_CONT_PERIOD_DOUBLING) {
			c.budget += s->max_points;
			rc = cn_switch(&c, k, NULL, err);
		}
	/* A stop ends whatever was under way (a failed start, a location, a branch). */
	if (c.stopped && rc != GB_ENOMEM)
		rc = gb_error_set(err, GB_ECANCELED, "", "cancelled");
	res->wall_s = cn_now() - t0;
	return rc;
}

void gb_cont_result_clear(gb_cont_result *res)
{
	int k;

	if (res == NULL)
		return;
	for (k = 0; k < GB_CONT_BRANCH_MAX; k++)
		free(res->br[k].pt);
	memset(res, 0, sizeof *res);
}

const char *gb_cont_bif_name(int type)
{
	switch (type) {
	case GB_CONT_FOLD:
		return "fold";
	case GB_CONT_PERIOD_DOUBLING:
		return "period_doubling";
	case GB_CONT_BRANCH_POINT:
		return "branch_point";
	default:
		return "unknown";
	}
}

const char *gb_cont_end_name(int end)
{
	switch (end) {
	case GB_CONT_END_START:
		return "bifurcation";
	case GB_CONT_END_BOUND:
		return "bound";
	case GB_CONT_END_POINTS:
		return "max_points";
	case GB_CONT_END_STEP:
		return "step";
	case GB_CONT_END_REJOIN:
		return "rejoined";
	default:
		return "unknown";
	}
}
