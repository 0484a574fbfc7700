/*
 * test_ihb_torque.c: harmonic balance and shooting with an open-loop torque m(tau)
 * (core/ihb.h, core/shooting.h; MODEL.md's v = ... - J11 m), against closed forms and
 * against each other:
 *   - constant torque m = 0.2 with gamma = 0: the q T solution is the shifted hanging
 *     equilibrium (0, pi - asin m, 0) (v = J11 (sin beta - m) = 0), to 1e-10;
 *   - periodic torque a sin(2 eta tau) with gamma = 0 and a = 1e-4: the orbit is the
 *     linear response y = Im[(i w I - A)^-1 b a e^(i w tau)] about (0, pi, 0), A the
 *     closed-form linearisation of MODEL.md and b = dF/dm = -J11 (B, 0, K) / A(pi)
 *     (K = J33, B = -J13); the quadratic terms of the model leave O(a^2): checked to
 *     1e-3 of the response's amplitude at 32 times over T;
 *   - constant torque 0.1 with gamma = 0.5, and a periodic torque 0.1 sin(eta tau / 2)
 *     (omega / eta = 1/2: the orbit has period 2 T, q = 2, harmonic 1 of eta / 2) with
 *     gamma = 0.5: the IHB orbit at N = 32 equals shooting's with the same torque
 *     (Newton to 1e-11, dop853 at rtol 1e-12; the integrated orbit) to 1e-8 on the
 *     section, and the multipliers agree to 1e-6 of |mu1| (the orbits contract
 *     strongly: |mu1| ~ 1e-5 over T);
 *   - shooting with a square-wave torque (frequency 2 / T, so the map over T is that of
 *     a periodic system): the orbit found closes when integrated again by the plain
 *     (not variational) integrator with the switches, to 1e-8;
 *   - refused, with the reason: a square wave in IHB, an irrational omega / eta, a
 *     period q T the torque's period does not divide (omega = eta / 2 with q = 1), a
 *     torque harmonic above N; shooting with t_on after the section time.
 */
#include <complex.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/ihb.h"
#include "core/shooting.h"
#include "tests/test.h"

static const gb_ode_opts opts = { .rtol = 1e-12, .atol = 1e-14 };

static double sec_dist(const double *a, const double *b, int q)
{
	double d = 0;
	int k;

	for (k = 0; k < 3 * q; k++)
		d = fmax(d, fabs(k % 3 == 1 ? remainder(a[k] - b[k], 2 * M_PI) : a[k] - b[k]));
	return d;
}

/* The max distance of two sets of three multipliers over the best pairing. */
static double mult_dist(double a[3][2], double b[3][2])
{
	static const int P[6][3] = { { 0, 1, 2 }, { 0, 2, 1 }, { 1, 0, 2 }, { 1, 2, 0 },
				     { 2, 0, 1 }, { 2, 1, 0 } };
	double best = INFINITY;
	int p, k;

	for (p = 0; p < 6; p++) {
		double d = 0;

		for (k = 0; k < 3; k++)
			d = fmax(d, hypot(a[k][0] - b[P[p][k]][0], a[k][1] - b[P[p][k]][1]));
		best = fmin(best, d);
	}
	return best;
}

static gb_torque constant(double v)
{
	gb_torque t;

	memset(&t, 0, sizeof t);
	t.kind = GB_TORQUE_CONSTANT;
	t.amplitude = v;
	return t;
}

static gb_torque periodic(double a, double omega)
{
	gb_torque t;

	memset(&t, 0, sizeof t);
	t.kind = GB_TORQUE_PERIODIC;
	t.amplitude = a;
	t.omega = omega;
	return t;
}

/* IHB at N from a trajectory guess from x0 (transient tp periods), with torque tq. */
static gb_status solve(const gb_model *m, const gb_torque *tq, const double x0[3], long tp,
		       int q, int N, gb_ihb_result *r, gb_error *err)
{
	double *g = malloc(2 * (size_t)(2 * N + 1) * sizeof *g);
	long w = 0;
	gb_ihb_spec s;
	gb_status rc;

	memset(r, 0, sizeof *r);
	if (g == NULL)
		return GB_ENOMEM;
	rc = gb_ihb_guess_trajectory_torque(m, tq, x0, tp, q, N, &gb_stepper_dop853, &opts, g,
					    &w, NULL, NULL, NULL, err);
	if (rc == GB_OK) {
		memset(&s, 0, sizeof s);
		s.model = *m;
		s.q = q;
		s.N = N;
		s.winding = w;
		s.guess = g;
		s.guess_N = N;
		s.tol = 1e-10;
		s.max_iter = 60;
		s.halving = 1;
		s.hill_N = 32;
		s.method = &gb_stepper_dop853;
		s.ode = opts;
		s.torque = *tq;
		rc = gb_ihb_run(&s, NULL, NULL, r, err);
	}
	free(g);
	return rc;
}

static void shoot(const gb_model *m, const gb_torque *tq, const double g[3], int q,
		  gb_shooting_result *r)
{
	gb_shooting_spec s;
	gb_error err = { 0 };

	memset(&s, 0, sizeof s);
	s.model = *m;
	s.q = q;
	memcpy(s.guess, g, sizeof s.guess);
	s.tol = 1e-11;
	s.max_iter = 50;
	s.method = &gb_stepper_dop853;
	s.ode = opts;
	s.torque = *tq;
	GB_CHECK(gb_shooting_run(&s, NULL, NULL, r, &err) == GB_OK, "shooting: %s", err.msg);
}

static void test_constant_equilibrium(void)
{
	gb_model m;
	gb_torque tq = constant(0.2);
	double x0[3] = { 0.05, M_PI - 0.1, 0 }, x[3];
	gb_ihb_result r;
	gb_error err = { 0 };
	int k;

	gb_model_init_paper(&m);
	m.gamma = 0;
	GB_CHECK(solve(&m, &tq, x0, 60, 1, 8, &r, &err) == GB_OK, "equilibrium: %s", err.msg);
	for (k = 0; k < 8; k++) {
		gb_ihb_eval(&r, k * gb_model_period(&m) / 8, x);
		GB_CHECK_ABS(x[0], 0, 1e-10, "equilibrium x1 at %d/8 T", k);
		GB_CHECK_ABS(remainder(x[1] - (M_PI - asin(0.2)), 2 * M_PI), 0, 1e-10,
			     "equilibrium beta = pi - asin m at %d/8 T", k);
		GB_CHECK_ABS(x[2], 0, 1e-10, "equilibrium x3 at %d/8 T", k);
	}
	GB_CHECK(r.stable, "the shifted hanging equilibrium is stable");
	gb_ihb_result_clear(&r);
}

/* x = (iw I - A)^-1 b by Gaussian elimination (3x3 complex, partial pivoting). */
static void csolve(double complex a[3][3], double complex b[3], double complex x[3])
{
	int i, j, k, p;

	for (k = 0; k < 3; k++) {
		for (p = k, i = k + 1; i < 3; i++)
			if (cabs(a[i][k]) > cabs(a[p][k]))
				p = i;
		for (j = 0; j < 3; j++) {
			double complex t = a[k][j];

			a[k][j] = a[p][j];
			a[p][j] = t;
		}
		{
			double complex t = b[k];

			b[k] = b[p];
			b[p] = t;
		}
		for (i = k + 1; i < 3; i++) {
			double complex f = a[i][k] / a[k][k];

			for (j = k; j < 3; j++)
				a[i][j] -= f * a[k][j];
			b[i] -= f * b[k];
		}
	}
	for (i = 2; i >= 0; i--) {
		double complex s = b[i];

		for (j = i + 1; j < 3; j++)
			s -= a[i][j] * x[j];
		x[i] = s / a[i][i];
	}
}

static void test_periodic_linear(void)
{
	gb_model m;
	const double amp = 1e-4;
	gb_torque tq;
	double x0[3] = { 0, M_PI, 0 }, x[3], a, w, ymax = 0, dmax = 0;
	double complex A[3][3], b[3], y[3];
	gb_ihb_result r;
	gb_error err = { 0 };
	int i, k;

	gb_model_init_paper(&m);
	m.gamma = 0;
	w = 2 * m.eta;
	tq = periodic(amp, w);
	a = 1 / (m.J11 * m.J33 - m.J13 * m.J13);
	/* MODEL.md's linearisation at (0, pi, 0), and iw I - A */
	{
		double J[3][3] = { { -a * m.J11 * m.k1, a * m.J13 * m.J11, a * m.J13 * m.k2 },
				   { 0, 0, 1 },
				   { a * m.J13 * m.k1, -a * m.J33 * m.J11, -a * m.J33 * m.k2 } };

		for (i = 0; i < 3; i++)
			for (k = 0; k < 3; k++)
				A[i][k] = (i == k ? I * w : 0) - J[i][k];
	}
	b[0] = -m.J11 * (-m.J13) * a * amp;
	b[1] = 0;
	b[2] = -m.J11 * m.J33 * a * amp;
	csolve(A, b, y);
	GB_CHECK(solve(&m, &tq, x0, 60, 1, 8, &r, &err) == GB_OK, "linear: %s", err.msg);
	for (k = 0; k < 32; k++) {
		double t = k * gb_model_period(&m) / 32;
		double complex e = cexp(I * w * t);

		gb_ihb_eval(&r, t, x);
		x[1] = remainder(x[1] - M_PI, 2 * M_PI);
		for (i = 0; i < 3; i++) {
			double lin = cimag(y[i] * e);

			ymax = fmax(ymax, fabs(lin));
			dmax = fmax(dmax, fabs(x[i] - lin));
		}
	}
	printf("linear response: amplitude %.3e, |IHB - linear| %.3e\n", ymax, dmax);
	GB_CHECK(ymax > 1e-5, "the response is not zero (%.3g)", ymax);
	GB_CHECK(dmax <= 1e-3 * ymax, "IHB = the linear response to 1e-3 of it: %.3g", dmax);
	gb_ihb_result_clear(&r);
}

/* IHB against shooting with the same torque, at gamma. */
static void test_against_shooting(const char *what, const gb_torque *tq, double gamma, int q)
{
	gb_model m;
	double x0[3] = { 0, M_PI - 0.2, 0 }, d, dm, mu1;
	gb_ihb_result r;
	gb_shooting_result sr;
	gb_error err = { 0 };

	gb_model_init_paper(&m);
	m.gamma = gamma;
	GB_CHECK(solve(&m, tq, x0, 80, q, 32, &r, &err) == GB_OK, "%s: %s", what, err.msg);
	shoot(&m, tq, r.section, q, &sr);
	d = sec_dist(r.section, sr.section, q);
	dm = mult_dist(r.mult, sr.mult);
	mu1 = hypot(sr.mult[0][0], sr.mult[0][1]);
	printf("%s: |IHB - shooting| %.2e (tail %.2e), multipliers %.2e (IHB's own refinement "
	       "%.2e), mu1 %.6g%+.6gi, period %d T\n", what, d, r.tail, dm, r.mult_error,
	       sr.mult[0][0], sr.mult[0][1], r.period);
	GB_CHECK(d <= 1e-8, "%s: the IHB orbit is shooting's to 1e-8 (%.3g)", what, d);
	GB_CHECK(dm <= 1e-6 * mu1, "%s: multipliers to 1e-6 of |mu1| (%.3g)", what, dm);
	GB_CHECK(r.mult_error >= 0 && r.mult_error <= 1e-6 * mu1, "%s: IHB's reference "
		 "refinement took the torque (%.3g)", what, r.mult_error);
	GB_CHECK(r.period == q, "%s: minimal period %d T (want %d)", what, r.period, q);
	gb_shooting_result_clear(&sr);
	gb_ihb_result_clear(&r);
}

static void test_square_shooting(void)
{
	gb_model m;
	gb_torque tq;
	gb_shooting_result sr;
	double x0[3] = { 0, M_PI - 0.2, 0 }, out[6];
	gb_error err = { 0 };

	gb_model_init_paper(&m);
	m.gamma = 0.5;
	memset(&tq, 0, sizeof tq);
	tq.kind = GB_TORQUE_SQUARE;
	tq.amplitude = 0.1;
	tq.frequency = 2 / gb_model_period(&m);
	shoot(&m, &tq, x0, 1, &sr);
	GB_CHECK(gb_shooting_orbit_torque(&m, &tq, &gb_stepper_dop853, &opts, sr.section, 1, 2,
					  out, NULL, NULL, &err) == GB_OK, "%s", err.msg);
	printf("square wave: shooting residual %.2e, re-integrated closing %.2e, mu1 %.6g\n",
	       sr.residual, sec_dist(out + 3, sr.section, 1), hypot(sr.mult[0][0], sr.mult[0][1]));
	GB_CHECK(sec_dist(out + 3, sr.section, 1) <= 1e-8, "square: the orbit closes");
	{
		/* without the torque the same state does not close: the torque was felt */
		GB_CHECK(gb_shooting_orbit(&m, &gb_stepper_dop853, &opts, sr.section, 1, 2, out,
					   NULL, NULL, &err) == GB_OK, "%s", err.msg);
		GB_CHECK(sec_dist(out + 3, sr.section, 1) > 1e-4, "square: torque felt");
	}
	gb_shooting_result_clear(&sr);
}

static void test_refused(void)
{
	gb_model m;
	gb_torque tq;
	gb_error err;
	long k = -1;

	gb_model_init_paper(&m);
	memset(&tq, 0, sizeof tq);
	tq.kind = GB_TORQUE_SQUARE;
	tq.amplitude = 0.1;
	tq.frequency = 1 / gb_model_period(&m);
	memset(&err, 0, sizeof err);
	GB_CHECK(gb_ihb_torque_check(&m, &tq, 1, 32, NULL, &err) == GB_EINVAL &&
		 strcmp(err.field, "torque/type") == 0, "square refused (%s)", err.field);
	tq = periodic(0.1, sqrt(2) * m.eta);
	memset(&err, 0, sizeof err);
	GB_CHECK(gb_ihb_torque_check(&m, &tq, 4, 32, NULL, &err) == GB_EINVAL &&
		 strcmp(err.field, "torque/omega") == 0, "irrational refused (%s)", err.field);
	printf("irrational: %s\n", err.msg);
	tq = periodic(0.1, m.eta / 2);
	memset(&err, 0, sizeof err);
	GB_CHECK(gb_ihb_torque_check(&m, &tq, 1, 32, NULL, &err) == GB_EINVAL,
		 "eta / 2 with q = 1 refused");
	GB_CHECK(gb_ihb_torque_check(&m, &tq, 2, 32, &k, &err) == GB_OK && k == 1,
		 "eta / 2 with q = 2: harmonic 1 (%ld)", k);
	tq = periodic(0.1, 5 * m.eta);
	memset(&err, 0, sizeof err);
	GB_CHECK(gb_ihb_torque_check(&m, &tq, 1, 4, NULL, &err) == GB_EINVAL &&
		 strcmp(err.field, "harmonics") == 0, "harmonic 5 > N = 4 refused");
	tq = constant(0.1);
	tq.t_on = 1;
	memset(&err, 0, sizeof err);
	GB_CHECK(gb_shooting_torque_fits(&tq, gb_model_period(&m), 0, NULL, &err) == GB_EINVAL &&
		 strcmp(err.field, "torque/t_on") == 0, "shooting: t_on after t0 refused");
	GB_CHECK(gb_ihb_torque_check(&m, &tq, 1, 4, NULL, &err) == GB_OK,
		 "ihb: t_on not used (the orbit has no switch-on)");
}

int main(void)
{
	gb_torque c = constant(0.1), p;
	gb_model m;

	gb_model_init_paper(&m);
	p = periodic(0.1, m.eta / 2);
	test_constant_equilibrium();
	test_periodic_linear();
	test_against_shooting("constant 0.1, gamma 0.5", &c, 0.5, 1);
	test_against_shooting("periodic 0.1 sin(eta tau / 2), gamma 0.5", &p, 0.5, 2);
	test_square_shooting();
	test_refused();
	return gb_test_done();
}
