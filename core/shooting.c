/*
 * shooting.c: Newton on the q-th iterate of the stroboscopic map (see shooting.h).
 *
 * Each iteration integrates the 12 variational variables once over q T (the state lands
 * exactly on every t0 + n T), solves the 3x3 system (Phi - I) dx = -F by LU with partial
 * pivoting, and accepts the step when |F| does not grow, else halves it. beta enters F
 * unwrapped: the winding term 2 pi w makes a rotating orbit a fixed point of F.
 */
#include "core/shooting.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <gsl/gsl_eigen.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_matrix.h>

#include "core/variational.h"

static double sh_now(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void sh_stats_add(gb_ode_stats *acc, const gb_ode_stats *s)
{
	acc->nfe += s->nfe;
	acc->accepted += s->accepted;
	acc->rejected += s->rejected;
	acc->err_sum += s->err_sum;
	acc->err_max = fmax(acc->err_max, s->err_max);
	if (s->accepted > 0) {
		acc->h_min = acc->h_min > 0 ? fmin(acc->h_min, s->h_min) : s->h_min;
		acc->h_max = fmax(acc->h_max, s->h_max);
	}
}

gb_status gb_shooting_map(const gb_model *m, const gb_stepper_type *method,
			  const gb_ode_opts *opts, double t0, const double x0[3], int q,
			  double *section, double x_end[3], double phi[9], gb_ode_stats *stats,
			  gb_progress_fn progress, void *ctx, gb_error *err)
{
	return gb_shooting_map_torque(m, NULL, method, opts, t0, x0, q, section, x_end, phi,
				      stats, progress, ctx, err);
}

gb_status gb_shooting_step(gb_ode *ode, const gb_torque *torque, long *piece,
			   double *t_switch, double t1)
{
	double sliver = GB_SHOOTING_SLIVER * fmax(fabs(t1), 1.0);
	int onto = *t_switch <= t1 + sliver;
	double stop = onto && *t_switch >= t1 - sliver ? t1 : fmin(t1, *t_switch);
	gb_status rc = gb_ode_step(ode, stop);

	if (rc == GB_OK && onto && gb_ode_t(ode) == stop) {
		++*piece;
		*t_switch = gb_torque_switch_after(torque, *piece);
		rc = gb_ode_refresh(ode);
	}
	return rc;
}

gb_status gb_shooting_map_torque(const gb_model *m, const gb_torque *torque,
				 const gb_stepper_type *method, const gb_ode_opts *opts,
				 double t0, const double x0[3], int q, double *section,
				 double x_end[3], double phi[9], gb_ode_stats *stats,
				 gb_progress_fn progress, void *ctx, gb_error *err)
{
	gb_torque none;
	gb_variational var;
	gb_ode_system sys;
	gb_ode *ode;
	double y[12], T = gb_model_period(m), t_switch;
	gb_status rc;
	int n, k = 0;

	memset(&none, 0, sizeof none);
	if (torque == NULL)
		torque = &none;
	memset(&var, 0, sizeof var);
	var.model = m;
	var.torque = torque;
	var.piece = gb_torque_piece(torque, t0);
	gb_variational_init(&var, x0, y);
	sys = gb_variational_system(&var);
	ode = gb_ode_new(method, &sys, opts, err);
	if (ode == NULL)
		return err ? err->code : GB_ENOMEM;
	rc = gb_ode_reset(ode, t0, y);
	t_switch = gb_torque_switch_after(torque, var.piece);
	for (n = 0; rc == GB_OK && n < q; n++) {
		double t1 = t0 + (double)(n + 1) * T;

		if (section != NULL)
			memcpy(section + 3 * n, gb_ode_x(ode), 3 * sizeof(double));
		while (rc == GB_OK && gb_ode_t(ode) < t1) {
			if (progress != NULL && ++k % GB_SHOOTING_CHECK_STEPS == 0 &&
			    progress((n + (gb_ode_t(ode) - t1 + T) / T) / q, ctx) != 0)
				rc = GB_ECANCELED;
			else
				rc = gb_shooting_step(ode, torque, &var.piece, &t_switch, t1);
		}
		if (rc == GB_OK && progress != NULL && progress((n + 1.0) / q, ctx) != 0)
			rc = GB_ECANCELED;
	}
	if (rc == GB_ECANCELED) {
		gb_error_set(err, rc, "", "cancelled");
		goto out;
	}
	if (rc != GB_OK) {
		gb_error_set(err, rc, "integrator", "integration failed at tau = %.17g: %s",
			     gb_ode_t(ode), gb_status_str(rc));
		goto out;
	}
	memcpy(x_end, gb_ode_x(ode), 3 * sizeof(double));
	if (phi != NULL)
		memcpy(phi, gb_ode_x(ode) + 3, 9 * sizeof(double));
out:
	if (stats != NULL)
		sh_stats_add(stats, gb_ode_get_stats(ode));
	gb_ode_free(ode);
	return rc;
}

/* A whole number r of cycles per period, within the relative tolerance; -1 if not. */
static long sh_whole(double r)
{
	double k = nearbyint(r);

	if (!(fabs(r - k) <= GB_SHOOTING_TORQUE_RATIO_TOL * fmax(1.0, fabs(r))) || k < 1 ||
	    k > 1e9)
		return -1;
	return (long)k;
}

gb_status gb_shooting_torque_fits(const gb_torque *torque, double P, double t0,
				  long *harmonic, gb_error *err)
{
	long k = 0;

	if (harmonic != NULL)
		*harmonic = 0;
	if (torque == NULL || torque->kind == GB_TORQUE_NONE)
		return GB_OK;
	if (torque->t_on > t0)
		return gb_error_set(err, GB_EINVAL, "torque/t_on", "t_on = %.17g is after the "
				    "section time %.17g: the map from there is not that of a "
				    "periodic system", torque->t_on, t0);
	if (torque->kind == GB_TORQUE_PERIODIC && torque->omega != 0) {
		double r = fabs(torque->omega) * P / (2 * M_PI);

		k = sh_whole(r);
		if (k < 0)
			return gb_error_set(err, GB_EINVAL, "torque/omega", "the torque's period "
					    "2 pi / omega = %.17g does not divide the period "
					    "P = %.17g (omega P / 2 pi = %.17g, not a whole number): "
					    "the torqued system does not repeat with P",
					    2 * M_PI / fabs(torque->omega), P, r);
	} else if (torque->kind == GB_TORQUE_SQUARE) {
		double r = torque->frequency * P;

		k = sh_whole(r);
		if (k < 0)
			return gb_error_set(err, GB_EINVAL, "torque/frequency", "the square "
					    "wave's period 1 / frequency = %.17g does not divide the "
					    "period P = %.17g (frequency P = %.17g, not a whole "
					    "number): the torqued system does not repeat with P",
					    1 / torque->frequency, P, r);
	}
	if (harmonic != NULL)
		*harmonic = k;
	return GB_OK;
}

typedef struct sh_plain {
	const gb_model *m;        /* borrowed */
	const gb_torque *torque;  /* borrowed, never NULL */
	long piece;               /* its piece, maintained at the switches */
} sh_plain;

static int sh_rhs(double t, const double *x, double *dx, void *params)
{
	const sh_plain *p = params;

	gb_model_rhs(p->m, t, x, gb_torque_value(p->torque, p->piece, t), dx);
	return 0;
}

gb_status gb_shooting_orbit(const gb_model *m, const gb_stepper_type *method,
			    const gb_ode_opts *opts, const double x0[3], int q, int n, double *out,
			    gb_progress_fn progress, void *ctx, gb_error *err)
{
	return gb_shooting_orbit_torque(m, NULL, method, opts, x0, q, n, out, progress, ctx,
					err);
}

gb_status gb_shooting_orbit_torque(const gb_model *m, const gb_torque *torque,
				   const gb_stepper_type *method, const gb_ode_opts *opts,
				   const double x0[3], int q, int n, double *out,
				   gb_progress_fn progress, void *ctx, gb_error *err)
{
	gb_torque none;
	sh_plain pl = { m, torque, 0 };
	gb_ode_system sys = { sh_rhs, 3, &pl, NULL, NULL };
	gb_ode *ode;
	double h = q * gb_model_period(m) / (n - 1), t_switch;
	gb_status rc;
	long steps = 0;
	int k;

	memset(&none, 0, sizeof none);
	if (torque == NULL)
		pl.torque = torque = &none;
	pl.piece = gb_torque_piece(torque, 0.0);
	t_switch = gb_torque_switch_after(torque, pl.piece);
	ode = gb_ode_new(method, &sys, opts, err);
	if (ode == NULL)
		return err ? err->code : GB_ENOMEM;
	rc = gb_ode_reset(ode, 0.0, x0);
	for (k = 0; rc == GB_OK && k < n; k++) {
		while (rc == GB_OK && gb_ode_t(ode) < k * h) {
			if (progress != NULL && ++steps % GB_SHOOTING_CHECK_STEPS == 0 &&
			    progress(gb_ode_t(ode) / ((n - 1) * h), ctx) != 0)
				rc = GB_ECANCELED;
			else
				rc = gb_shooting_step(ode, torque, &pl.piece, &t_switch, k * h);
		}
		if (rc == GB_OK)
			memcpy(out + 3 * k, gb_ode_x(ode), 3 * sizeof(double));
	}
	if (rc == GB_ECANCELED)
		gb_error_set(err, rc, "", "cancelled");
	else if (rc != GB_OK)
		gb_error_set(err, rc, "integrator", "integration failed at tau = %.17g",
			     gb_ode_t(ode));
	gb_ode_free(ode);
	return rc;
}

gb_status gb_shooting_eigen3(const double a[9], double mult[3][2])
{
	double c[9];
	gsl_eigen_nonsymm_workspace *w = gsl_eigen_nonsymm_alloc(3);
	gsl_vector_complex *ev = gsl_vector_complex_alloc(3);
	gsl_matrix_view A = gsl_matrix_view_array(c, 3, 3);
	gb_status rc = GB_OK;
	int i, j;

	memcpy(c, a, sizeof c);
	if (w == NULL || ev == NULL) {
		rc = GB_ENOMEM;
		goto out;
	}
	if (gsl_eigen_nonsymm(&A.matrix, ev, w) != 0) {
		rc = GB_ENOCONV;
		goto out;
	}
	for (i = 0; i < 3; i++) {
		mult[i][0] = GSL_REAL(gsl_vector_complex_get(ev, (size_t)i));
		mult[i][1] = GSL_IMAG(gsl_vector_complex_get(ev, (size_t)i));
	}
	for (i = 1; i < 3; i++)          /* insertion sort by modulus, largest first */
		for (j = i; j > 0 && hypot(mult[j][0], mult[j][1]) >
					hypot(mult[j - 1][0], mult[j - 1][1]); j--) {
			double r = mult[j][0], im = mult[j][1];

			mult[j][0] = mult[j - 1][0];
			mult[j][1] = mult[j - 1][1];
			mult[j - 1][0] = r;
			mult[j - 1][1] = im;
		}
out:
	gsl_vector_complex_free(ev);
	gsl_eigen_nonsymm_free(w);
	return rc;
}

/* F = x_end - x - (0, 2 pi w, 0); returns its max-norm. */
static double sh_defect(const double x[3], const double x_end[3], long w, double F[3])
{
	F[0] = x_end[0] - x[0];
	F[1] = x_end[1] - x[1] - 2 * M_PI * (double)w;
	F[2] = x_end[2] - x[2];
	return fmax(fabs(F[0]), fmax(fabs(F[1]), fabs(F[2])));
}

/* Solve (Phi - I) dx = -F; GB_ENOCONV when singular. */
static gb_status sh_newton_step(const double phi[9], const double F[3], double dx[3])
{
	double a[9], b[3];
	gsl_matrix_view A = gsl_matrix_view_array(a, 3, 3);
	gsl_vector_view B = gsl_vector_view_array(b, 3);
	gsl_vector_view X = gsl_vector_view_array(dx, 3);
	gsl_permutation *perm = gsl_permutation_alloc(3);
	int i, sgn;
	gb_status rc = GB_OK;

	if (perm == NULL)
		return GB_ENOMEM;
	for (i = 0; i < 9; i++)
		a[i] = phi[i] - ((i % 4) == 0 ? 1.0 : 0.0);
	for (i = 0; i < 3; i++)
		b[i] = -F[i];
	if (gsl_linalg_LU_decomp(&A.matrix, perm, &sgn) != 0 ||
	    fabs(gsl_linalg_LU_det(&A.matrix, sgn)) < 1e-300 ||
	    gsl_linalg_LU_solve(&A.matrix, perm, &B.vector, &X.vector) != 0)
		rc = GB_ENOCONV;
	for (i = 0; rc == GB_OK && i < 3; i++)
		if (!isfinite(dx[i]))
			rc = GB_ENOCONV;
	gsl_permutation_free(perm);
	return rc;
}

static gb_status sh_check(const gb_shooting_spec *s, gb_error *err)
{
	gb_status rc = gb_model_check(&s->model, err);

	if (rc == GB_OK)
		rc = gb_model_check_state(&s->model, s->guess, "initial", err);
	if (rc != GB_OK)
		return rc;
	if (s->q < 1 || s->q > GB_SHOOTING_Q_MAX)
		return gb_error_set(err, GB_EINVAL, "q", "q = %d must be in 1..%d", s->q,
				    GB_SHOOTING_Q_MAX);
	if (!(s->tol > 0) || !isfinite(s->tol))
		return gb_error_set(err, GB_EINVAL, "tol", "tol must be positive");
	if (s->max_iter < 1 || s->max_iter > GB_SHOOTING_ITER_MAX)
		return gb_error_set(err, GB_EINVAL, "max_iter", "max_iter must be in 1..%d",
				    GB_SHOOTING_ITER_MAX);
	if (s->method == NULL)
		return gb_error_set(err, GB_EINVAL, "integrator", "no integration method");
	if (!(fabs(s->t0_shift) <= 1e6))
		return gb_error_set(err, GB_EINVAL, "t0_shift", "t0_shift must be finite, "
				    "|t0_shift| <= 1e6");
	rc = gb_torque_check(&s->torque, err);
	if (rc == GB_OK)
		rc = gb_shooting_torque_fits(&s->torque, s->q * gb_model_period(&s->model),
					     (double)s->t0_periods * gb_model_period(&s->model) +
					     s->t0_shift, NULL, err);
	return rc;
}

gb_status gb_shooting_run(const gb_shooting_spec *s, gb_progress_fn progress, void *ctx,
			  gb_shooting_result *res, gb_error *err)
{
	double x[3], xe[3], phi[9] = {0}, F[3], fn = INFINITY, t_start = sh_now(), t0;
	gb_progress_span span;
	gb_status rc;
	int it, i;

	memset(res, 0, sizeof *res);
	rc = sh_check(s, err);
	if (rc != GB_OK)
		return rc;
	res->q = s->q;
	res->section = malloc(3 * (size_t)s->q * sizeof *res->section);
	if (res->section == NULL)
		return gb_error_set(err, GB_ENOMEM, "", "out of memory");
	t0 = (double)s->t0_periods * gb_model_period(&s->model) + s->t0_shift;
	memcpy(x, s->guess, sizeof x);
	/* The flow is 2 pi-periodic in beta: start from the copy in (-pi, pi], so that the
	 * relative tolerance does not act on a large |beta| of a long rotation. */
	x[1] = remainder(x[1], 2 * M_PI);
	span.fn = progress;
	span.ctx = ctx;
	span.lo = 0;
	span.hi = 1.0 / s->max_iter;
	rc = gb_shooting_map_torque(&s->model, &s->torque, s->method, &s->ode, t0, x, s->q,
				    res->section, xe, phi, &res->stats,
				    gb_progress_span_of(&span), &span, err);
	if (rc != GB_OK)
		goto out;
	res->winding = s->winding_given ? s->winding
					: (long)lround((xe[1] - x[1]) / (2 * M_PI));
	fn = sh_defect(x, xe, res->winding, F);
	res->history[0] = fn;
	for (it = 0; it < s->max_iter; it++) {
		double dx[3], xt[3], xet[3], phit[9], Ft[3], ft = INFINITY, lam = 1;
		int h;

		if (progress != NULL && progress((double)it / s->max_iter, ctx) != 0) {
			rc = gb_error_set(err, GB_ECANCELED, "", "cancelled");
			goto out;
		}
		rc = sh_newton_step(phi, F, dx);
		if (rc != GB_OK) {
			gb_error_set(err, rc, "", "the Newton matrix Phi - I is singular at "
				     "iteration %d (a multiplier at +1)", it);
			goto out;
		}
		for (h = 0; h <= GB_SHOOTING_HALVINGS; h++, lam *= 0.5) {
			for (i = 0; i < 3; i++)
				xt[i] = x[i] + lam * dx[i];
			span.lo = (double)it / s->max_iter;
			span.hi = (it + 1.0) / s->max_iter;
			rc = gb_shooting_map_torque(&s->model, &s->torque, s->method, &s->ode,
						    t0, xt, s->q, res->section, xet, phit,
						    &res->stats, gb_progress_span_of(&span),
						    &span, err);
			if (rc == GB_ECANCELED)
				goto out;
			if (rc == GB_OK)
				ft = sh_defect(xt, xet, res->winding, Ft);
			/* A full step is always taken once |dx| is at tol: |F| then sits at
			 * the integration error and need not decrease. */
			if (rc == GB_OK && isfinite(ft) &&
			    (ft <= fn || lam * fmax(fabs(dx[0]), fmax(fabs(dx[1]), fabs(dx[2]))) <=
						 s->tol))
				break;
		}
		if (h > GB_SHOOTING_HALVINGS) {
			rc = gb_error_set(err, GB_ENOCONV, "", "no Newton step decreased the "
					  "closing defect at iteration %d (|F| = %.3g)", it, fn);
			goto out;
		}
		memcpy(x, xt, sizeof x);
		memcpy(phi, phit, sizeof phi);
		memcpy(F, Ft, sizeof F);
		fn = ft;
		res->iterations = it + 1;
		res->history[it + 1] = fn;
		res->step = lam * fmax(fabs(dx[0]), fmax(fabs(dx[1]), fabs(dx[2])));
		if (res->step <= s->tol)
			break;
	}
	if (res->step > s->tol) {
		rc = gb_error_set(err, GB_ENOCONV, "", "Newton did not reach tol = %.3g in %d "
				  "iterations (last step %.3g, |F| = %.3g)", s->tol, s->max_iter,
				  res->step, fn);
		goto out;
	}
out:
	res->residual = fn;
	memcpy(res->monodromy, phi, sizeof phi);
	if (rc == GB_OK && gb_shooting_eigen3(phi, res->mult) != GB_OK)
		rc = gb_error_set(err, GB_ENOCONV, "", "the eigenvalue solver failed");
	if (rc == GB_OK) {
		res->stable = 1;
		for (i = 0; i < 3; i++)
			if (!(hypot(res->mult[i][0], res->mult[i][1]) < 1))
				res->stable = 0;
	}
	res->wall_s = sh_now() - t_start;
	return rc;
}

void gb_shooting_result_clear(gb_shooting_result *res)
{
	if (res == NULL)
		return;
	free(res->section);
	memset(res, 0, sizeof *res);
}

int gb_shooting_min_period(const double *section, int q, double tol)
{
	int d, n, k;

	for (d = 1; d < q; d++) {
		int same = 1;

		if (q % d != 0)
			continue;
		for (n = 0; same && n + d < q; n++)
			for (k = 0; k < 3; k++) {
				double e = section[3 * (n + d) + k] - section[3 * n + k];

				if (k == 1)
					e = remainder(e, 2 * M_PI);
				if (!(fabs(e) <= tol))
					same = 0;
			}
		if (same)
			return d;
	}
	return q;
}

void gb_shooting_nullvec(const double phi[9], double mu, double v[3])
{
	double a[9], best = -1, cr[3], n;
	int i, j, k;

	for (i = 0; i < 9; i++)
		a[i] = phi[i] - (i % 4 == 0 ? mu : 0.0);
	v[0] = 1;
	v[1] = v[2] = 0;
	for (i = 0; i < 3; i++)
		for (j = i + 1; j < 3; j++) {
			const double *r = a + 3 * i, *t = a + 3 * j;

			cr[0] = r[1] * t[2] - r[2] * t[1];
			cr[1] = r[2] * t[0] - r[0] * t[2];
			cr[2] = r[0] * t[1] - r[1] * t[0];
			n = sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]);
			if (n > best) {
				best = n;
				for (k = 0; k < 3; k++)
					v[k] = n > 0 ? cr[k] / n : v[k];
			}
		}
}

gb_status gb_shooting_run_minimal(const gb_shooting_spec *s, gb_progress_fn progress,
				  void *ctx, gb_shooting_result *res, int *period, int *tries,
				  gb_error *err)
{
	static const double scales[2] = { 0.02, 0.1 };
	gb_shooting_spec t;
	gb_shooting_result r;
	gb_ode_stats acc;
	double x0[3], phi[9], mult[3][2], scale;
	gb_status rc;
	int k, sg, sc;

	*tries = 1;
	rc = gb_shooting_run(s, progress, ctx, res, err);
	*period = rc == GB_OK ? gb_shooting_min_period(res->section, res->q, GB_PERIOD_TOL) : s->q;
	if (rc != GB_OK || *period == s->q)
		return rc;
	memcpy(x0, res->section, sizeof x0);
	memcpy(phi, res->monodromy, sizeof phi);
	memcpy(mult, res->mult, sizeof mult);
	acc = res->stats;
	scale = fmax(1.0, fmax(fabs(x0[0]), fabs(x0[2])));
	t = *s;
	for (k = 0; k < 3; k++) {
		double v[3];

		if (mult[k][1] != 0)
			continue;
		gb_shooting_nullvec(phi, mult[k][0], v);
		for (sc = 0; sc < 2; sc++)
			for (sg = -1; sg <= 1; sg += 2) {
				int i, d;

				for (i = 0; i < 3; i++)
					t.guess[i] = x0[i] + sg * scales[sc] * scale * v[i];
				memset(&r, 0, sizeof r);
				++*tries;
				rc = gb_shooting_run(&t, progress, ctx, &r, err);
				acc.nfe += r.stats.nfe;
				acc.accepted += r.stats.accepted;
				acc.rejected += r.stats.rejected;
				if (rc == GB_ECANCELED || rc == GB_ENOMEM) {
					gb_shooting_result_clear(&r);
					return rc;
				}
				d = rc == GB_OK ? gb_shooting_min_period(r.section, r.q, GB_PERIOD_TOL) : 0;
				if (d == s->q) {
					gb_shooting_result_clear(res);
					*res = r;
					res->stats = acc;
					*period = d;
					return GB_OK;
				}
				gb_shooting_result_clear(&r);
			}
	}
	res->stats = acc;
	return gb_error_set(err, GB_ENOCONV, "initial", "Newton on the %d T map found the %d T "
			    "orbit traversed %d times (its section points repeat after %d T), "
			    "and no restart displaced along its eigenvectors found an orbit of "
			    "minimal period %d T: try another initial state (or q = %d)", s->q,
			    *period, s->q / *period, *period, s->q, *period);
}
