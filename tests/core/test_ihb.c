/*
 * test_ihb.c: incremental harmonic balance (core/ihb.h) against shooting (core/shooting.h,
 * Newton to 1e-11 with dop853 at rtol 1e-12, the reference):
 *   - gamma = 2.9 from (-2, -3, -2): the rotating 1T orbit (winding +1) at N = 64, 128,
 *     256: the section state agrees with shooting within the solution's own tail
 *     estimate (the estimate is not optimistic), the distance falls by at least 4x per
 *     doubling of N, and the halving estimate bounds it too;
 *   - gamma = 2.7 from (1, 3, 0): the 2T oscillation (winding 0) at N = 128, 256
 *     (harmonics of Omega / 2), the same checks;
 *   - gamma = 2.9: the unstable partner of the 1T attractor (multiplier ~ 2.15), with
 *     the guess from a trajectory sampled from the shooting solution; IHB converges to it;
 *   - Hill's method and the monodromy give the same stability in every case, and at the
 *     largest N the monodromy's mu_1 matches shooting's (1T: 1e-3 relative; 2T, whose
 *     mu_1 = 0.0028 is near 0 and whose section is still 1e-3 off at N = 256: 1e-3
 *     absolute) and Hill's on 64 harmonics (1T: 2 per cent; 2T, 64 harmonics of
 *     Omega / 2, not converged: 0.01 absolute; its value is not resolved, the result's
 *     multiplier_error says so);
 *   - gamma = 3.0648 from (-2, -3, -2): the R+ 4T orbit (winding 4 per 4T, inside the
 *     scan's 4T window [3.0638, 3.0658]) at N = 256, 320, 384 harmonics of Omega / 4
 *     (64, 80, 96 of Omega: the 4T orbit needs 4x the harmonics of the 1T; measured
 *     distances 1.0e-1, 3.5e-3, 1.9e-3, and 5.8e-4 at N = 512, which costs 11 s and is
 *     left out): within the tail and halving estimates, falling by at least 1.5x per
 *     step; stability compared from N = 320 on (at 256 the section is 0.1 off and the
 *     monodromy there is unstable); mu_1 is near 0 (-0.0025 by shooting), so it is
 *     checked absolutely, to 0.05 (Hill's 64 harmonics of Omega / 4 resolve only the
 *     stability, not the value);
 *   - the residual (2-norm of the projected residual) is at most tol = 1e-10.
 */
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

static void shoot(const gb_model *m, const double g[3], int q, gb_shooting_result *r)
{
	gb_shooting_spec s;
	gb_error err = {0};

	memset(&s, 0, sizeof s);
	s.model = *m;
	s.q = q;
	memcpy(s.guess, g, sizeof s.guess);
	s.tol = 1e-11;
	s.max_iter = 50;
	s.method = &gb_stepper_dop853;
	s.ode = opts;
	GB_CHECK(gb_shooting_run(&s, NULL, NULL, r, &err) == GB_OK, "shooting: %s", err.msg);
}

/* IHB at each N from a trajectory guess; checks against the shooting solution sr. */
/*
 * How a series is judged: fall, the least factor by which the distance falls from one N
 * to the next; stab_from, the first index whose stability is compared (a coarse N may
 * sit on a neighbouring non-solution); mu_abs, 1 when tol_mu and tol_hill are absolute
 * (a strongly contracting orbit's mu_1 near 0 has no useful relative accuracy).
 */
typedef struct series_opts {
	double fall;
	int stab_from;
	int mu_abs;
	int hill_under;         /* 1: the 64-harmonic Hill matrix is under-resolved here */
} series_opts;

static const series_opts default_opts = { 4, 0, 0, 0 };

static void check_series(const char *what, const gb_model *m, const double x0[3], long tp,
			 int q, const int *Ns, int nN, const gb_shooting_result *sr, double tol_mu,
			 double tol_hill, const series_opts *o)
{
	double prev = INFINITY;
	int i;

	for (i = 0; i < nN; i++) {
		int N = Ns[i];
		double *g = malloc(2 * (size_t)(2 * N + 1) * sizeof *g), d, mu, mh;
		long w = 0;
		gb_ihb_spec s;
		gb_ihb_result r;
		gb_error err = {0};

		GB_CHECK(gb_ihb_guess_trajectory(m, x0, tp, q, N, &gb_stepper_dop853, &opts, g, &w,
						 NULL, NULL, NULL, &err) == GB_OK,
			 "%s: guess: %s", what, err.msg);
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
		s.hill_N = 64;
		s.method = &gb_stepper_dop853;
		s.ode = opts;
		GB_CHECK(gb_ihb_run(&s, NULL, NULL, &r, &err) == GB_OK, "%s N %d: %s", what, N,
			 err.msg);
		d = sec_dist(r.section, sr->section, q);
		mu = r.mult[0][0];
		mh = r.hill[0][0];
		printf("%s N %4d M %5d: %d iterations (%d with N/2), residual %.2e, |IHB - "
		       "shooting| %.2e, tail %.2e, halving %.2e, mu1 %.6g (Hill %.6g), "
		       "stable %d/%d, %.3f s\n", what, N, r.M, r.iterations, r.iterations_total,
		       r.residual, d, r.tail, r.halving, mu, mh, r.stable, r.hill_stable, r.wall_s);
		GB_CHECK(r.winding == sr->winding, "%s N %d: winding %ld (shooting %ld)", what, N,
			 r.winding, sr->winding);
		GB_CHECK(r.residual <= 1e-10, "%s N %d: residual %.3g (<= 1e-10)", what, N,
			 r.residual);
		GB_CHECK(d <= r.tail, "%s N %d: |IHB - shooting| %.3g within the tail estimate "
			 "%.3g", what, N, d, r.tail);
		GB_CHECK(r.halving < 0 || d <= r.halving, "%s N %d: within the halving estimate",
			 what, N);
		GB_CHECK(d <= prev / o->fall, "%s N %d: the distance %.3g falls by %g "
			 "(previous N: %.3g)", what, N, d, o->fall, prev);
		/* Hill on 64 harmonics: resolved for the 1T orbits solved on more (at N =
		 * 64, the same harmonics, it may fail: it does at 1T), never for 2T and 4T */
		GB_CHECK(o->hill_under ? !r.hill_resolved : N <= s.hill_N || r.hill_resolved,
			 "%s N %d: Hill resolved %d (under-resolved expected: %d; Liouville "
			 "defect %.3g)", what, N, r.hill_resolved, o->hill_under, r.hill_liouville);
		if (!r.hill_resolved)
			/* under-resolved: reported as such, never as numbers (Liouville's
			 * sum of the real parts is off by more than the 1e-2 (1 + |tr|)
			 * bound, which is >= 1e-2) */
			GB_CHECK(r.hill_liouville > 1e-2 && r.hill[0][0] == 0 && r.hill[0][1] == 0 &&
				 !r.hill_stable && r.hill_error == -1,
				 "%s N %d: no Hill multipliers (defect %.3g, mu %g, stable %d, "
				 "error %g)", what, N, r.hill_liouville, r.hill[0][0], r.hill_stable,
				 r.hill_error);
		else
			GB_CHECK(r.hill_liouville >= 0 && r.hill_liouville <= 2e-2,
				 "%s N %d: Hill's Liouville defect %.3g", what, N, r.hill_liouville);
		if (i >= o->stab_from)
			GB_CHECK(r.stable == sr->stable && (!r.hill_resolved || r.hill_stable == r.stable),
				 "%s N %d: stability monodromy %d, Hill %d, shooting %d", what, N,
				 r.stable, r.hill_stable, sr->stable);
		if (i == nN - 1 && o->mu_abs) {
			GB_CHECK_ABS(mu, sr->mult[0][0], tol_mu, "%s: mu_1 against shooting", what);
			if (r.hill_resolved)
				GB_CHECK_ABS(mh, sr->mult[0][0], tol_hill,
					     "%s: Hill's mu_1 against shooting", what);
		} else if (i == nN - 1) {
			GB_CHECK_REL(mu, sr->mult[0][0], tol_mu, "%s: mu_1 against shooting", what);
			if (r.hill_resolved)
				GB_CHECK_REL(mh, sr->mult[0][0], tol_hill,
					     "%s: Hill's mu_1 against shooting", what);
		}
		if (i == nN - 1) {
			/* Hill by Arnoldi (387 x 387 at 64 harmonics) against the whole
			 * spectrum of the same matrix by GSL's nonsymm (reference_solver: also
			 * GSL's LU for the solve, so the orbit differs by rounding only):
			 * the same three exponents, to 1e-8 (the Ritz values are kept at
			 * 1e-10 (1 + |mu|) backward error; the matrix is not normal). */
			gb_ihb_result r2;
			double dh = 0, n3;
			int k;

			s.reference_solver = 1;
			GB_CHECK(gb_ihb_run(&s, NULL, NULL, &r2, &err) == GB_OK,
				 "%s N %d (reference): %s", what, N, err.msg);
			/* up to conjugation: a multiplier near the negative axis is the
			 * family member at Im = +w0/2 or at -w0/2, the truncation's two
			 * nearly equal candidates (phase pi -/+ 1e-5 at 1T gamma 2.9) */
			for (k = 0; k < 3; k++)
				dh = fmax(dh, hypot(r.hill[k][0] - r2.hill[k][0],
						    fabs(r.hill[k][1]) - fabs(r2.hill[k][1])));
			printf("%s: Hill (%d harmonics) by %s, Liouville defect %.2e (whole "
			       "spectrum %.2e), |mu - mu(whole spectrum)| %.2e (%.4f s vs %.4f s)\n",
			       what, r.hill_N, r.hill_arnoldi ? "Arnoldi" : "the spectrum",
			       r.hill_liouville, r2.hill_liouville, dh,
			       r.wall_hill_s, r2.wall_hill_s);
			/* Arnoldi on every matrix above 1e8 flops; the whole spectrum of an
			 * under-resolved matrix (the 2T and 4T cases at 64 harmonics) fails
			 * Liouville's check as Arnoldi's pick does: no fallback to it */
			n3 = 3.0 * (2 * r.hill_N + 1);
			GB_CHECK(r.hill_arnoldi == (13 * n3 * n3 * n3 >= 1e8) && r2.hill_arnoldi == 0,
				 "%s: Hill by Arnoldi (%d), the reference by the spectrum (%d)", what,
				 r.hill_arnoldi, r2.hill_arnoldi);
			GB_CHECK(r2.hill_resolved == r.hill_resolved, "%s: the whole spectrum "
				 "resolved %d (defect %.3g), Arnoldi %d", what, r2.hill_resolved,
				 r2.hill_liouville, r.hill_resolved);
			if (r.hill_resolved)
				GB_CHECK(dh <= 1e-8, "%s: Arnoldi's Hill multipliers equal the "
					 "whole spectrum's (%.3g <= 1e-8)", what, dh);
			gb_ihb_result_clear(&r2);
		}
		prev = d;
		gb_ihb_result_clear(&r);
		free(g);
	}
}

int main(void)
{
	gb_model m;
	gb_shooting_result sr;
	double b[3] = { -2, -3, -2 }, a[3] = { 1, 3, 0 }, g[3], end[6];
	int N1[] = { 64, 128, 256 }, N2[] = { 128, 256 }, N3[] = { 256 }, N4[] = { 256, 320, 384 };
	/* 4T: 384 harmonics of Omega / 4 are 96 of Omega, where the 1T orbit is still 1e-2
	 * off; the distance falls exponentially but from 320 to 384 only by about 1.8. */
	series_opts opts4 = { 1.5, 1, 1, 1 };
	/* 2T: mu_1 = 0.0028 is near 0, so it is checked absolutely. */
	series_opts opts2 = { 4, 0, 1, 1 };
	int i;

	gb_model_init_paper(&m);
	m.gamma = 2.9;
	GB_CHECK(gb_shooting_orbit(&m, &gb_stepper_dop853, &opts, b, 300, 2, end, NULL, NULL,
				   NULL) == GB_OK, "transient");
	shoot(&m, end + 3, 1, &sr);
	GB_CHECK(sr.winding == 1 && sr.stable, "1T reference: winding %ld", sr.winding);
	check_series("1T gamma 2.9", &m, b, 300, 1, N1, 3, &sr, 1e-3, 0.02, &default_opts);
	gb_shooting_result_clear(&sr);

	/* The saddle: Newton from 0.05 off the winding -1 attractor (test_shooting). */
	GB_CHECK(gb_shooting_orbit(&m, &gb_stepper_dop853, &opts, a, 300, 2, end, NULL, NULL,
				   NULL) == GB_OK, "transient");
	for (i = 0; i < 3; i++)
		g[i] = end[3 + i] + 0.05;
	shoot(&m, g, 1, &sr);
	GB_CHECK(!sr.stable && sr.mult[0][0] > 1, "saddle reference: mu_1 %g", sr.mult[0][0]);
	check_series("saddle gamma 2.9", &m, sr.section, 0, 1, N3, 1, &sr, 1e-3, 0.02,
		     &default_opts);
	gb_shooting_result_clear(&sr);

	m.gamma = 2.7;
	GB_CHECK(gb_shooting_orbit(&m, &gb_stepper_dop853, &opts, a, 300, 2, end, NULL, NULL,
				   NULL) == GB_OK, "transient");
	shoot(&m, end + 3, 2, &sr);
	GB_CHECK(sr.winding == 0 && sr.stable, "2T reference: winding %ld", sr.winding);
	check_series("2T gamma 2.7", &m, a, 300, 2, N2, 2, &sr, 1e-3, 0.01, &opts2);
	gb_shooting_result_clear(&sr);

	/* R+ 4T (winding 4 per 4T) at gamma = 3.0648, inside the scan's 4T window. */
	m.gamma = 3.0648;
	GB_CHECK(gb_shooting_orbit(&m, &gb_stepper_dop853, &opts, b, 300, 2, end, NULL, NULL,
				   NULL) == GB_OK, "transient");
	shoot(&m, end + 3, 4, &sr);
	GB_CHECK(sr.winding == 4 && sr.stable, "4T reference: winding %ld", sr.winding);
	check_series("4T gamma 3.0648", &m, b, 300, 4, N4, 3, &sr, 0.05, 0.05, &opts4);
	gb_shooting_result_clear(&sr);
	return gb_test_done();
}
