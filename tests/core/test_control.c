/*
 * test_control.c: the checks of issue 13 on core/control, each against an independent
 * reference, at the paper's model (gb_model_init_paper) with dop853 at rtol 1e-10,
 * atol 1e-12 unless said:
 *
 *   - delayed feedback (y = beta_dot on the beta axis, tau_d = T, K = 0.03, on after
 *     20 T, 100 controlled periods) at gamma 3.069 (chaotic, +0.008) stabilises the
 *     period-1 orbit of the R+ branch left by its period doubling (multiplier -1.82,
 *     found here by core/shooting): the effort falls from 3e-5 to the integrator's
 *     floor (2e-12 measured; checked < 1e-8), the last section point equals the
 *     shooting orbit (1e-11 measured; checked 1e-8), the delay system's exponent is
 *     negative (-0.0106 +- 3.5e-4) and the same by the two-trajectory method (within 3
 *     combined errors); with tau_d = 1.001 T an effort of 1.2e-3 remains (checked
 *     > 1e-4);
 *   - the delay system's exponent with K = 0 (its history, stops and DDE tangent all
 *     running) equals core/lyapunov's and ln|mu_1| / T of the Floquet multiplier at
 *     gamma 3.041 (a stable period-1 orbit, mu_1 = -0.437) to 1e-6;
 *   - the saddle period-1 orbit at gamma 2.866 (left of the fold at 2.8642: one real
 *     multiplier 1.69 > 1, the odd-number limitation) is not stabilised for any K of
 *     -0.1 .. 0.3, from 1e-6 off it: small gains leave it for the node (1e-3 away or
 *     more), larger ones slow its escape but the delay system's exponent stays
 *     positive (K 0.3: +0.00133 +- 6e-7; K 1 slows it to 1e-6 -> 2.6e-6 in 60 periods,
 *     too slow for 60 periods to resolve the exponent's sign: +7e-4 +- 7e-4, so not
 *     in the list);
 *   - square-wave dither in sin(beta + d), amplitude 0.2, against the averaged system
 *     (cos(0.2) sin beta) over 4 periods from the stable period-1 orbit at 3.001: the
 *     max-norm error at 4 T is below 0.1 / f (f in cycles per tau unit: the O(1/f)
 *     ripple of beta_dot) and falls at order 1 (measured 0.97 .. 1.0; checked in
 *     [0.9, 1.1]) for f = 200 .. 1600 cycles per T;
 *   - adaptive (gamma, once per period, G linear, y = beta_dot at the section,
 *     epsilon 0.003) from the chaotic start at 3.069 with target the section value of
 *     the period-1 orbit at 3.041: mu settles to 3.041 (1e-8), and the uncontrolled
 *     system at the mu reached, from the controlled run's end, has the same section
 *     points (1e-8) and they are the shooting orbit's at 3.041;
 *   - the continuous adaptive law (mu' = epsilon G(ybar_n - x_s), ybar_n beta's mean over
 *     the period before nT, held; epsilon 0.006, 100 periods) from the same start, with
 *     target the mean of beta over the orbit at 3.041 (composite Simpson on 2001
 *     dense-output points of one period): mu settles to 3.041 (measured 7e-11 off;
 *     checked 1e-8), its drift and ripple over the last period below 1e-9 (measured
 *     2e-12, 9e-12), the orbit at 3.041 reached (2e-10; checked 1e-8), and the
 *     uncontrolled system at mu* keeps the point reached (6e-11; checked 1e-8, 100 times
 *     rtol); the closed loop's exponent by the tangent (-0.0052467 +- 5e-10) and by two
 *     trajectories (-0.0051988 +- 1e-4) agree within 3 combined errors;
 *   - bang-bang by the paper's law (rates = 1; y = alpha_dot on the alpha axis,
 *     tau_d = T, K = 0.01, delta 1e-3) at 3.069 (the plain relay is tests/api's): the switching fraction of the last quarter is below a third of the first
 *     period's, and |e| <= delta over the last quarter (to 1e-8, 100 times rtol: the
 *     switch time is located on one integration and the step to it is another);
 *   - the plain relay's exponent (y = alpha_dot, channel alpha, K 0.01, delta 0.2,
 *     tau_d = T / 2, on after 20 T, 60 periods) at gamma 3.041, where the relay switches
 *     36 times a period in a periodic regime (the switching fraction 0.41 in every
 *     period): the tangent with the saltation jumps at the switches and the second
 *     trajectory with its own relay agree (-0.030513 and -0.030634 measured; checked
 *     within 5e-4), and both are below -0.02 (the tangent without the jumps measured
 *     -0.010987: the test tells them apart); with delta 100 (the relay never switches)
 *     the exponent is the uncontrolled run's (-0.015789, the stable orbit's ln|mu_1| / T
 *     of test_exponent_k0) to 1e-8;
 *   - the effort: a constant torque's max and RMS are its value, m = A sin(eta tau +
 *     0.3)'s max A and RMS A / sqrt 2 in every period (1e-12; measured 6e-17: the max
 *     from the dense output between steps, at the step ends alone it was 3.6e-8 below
 *     A); in every controlled period of every run here, max >= RMS (to 1e-12 relative:
 *     with the RMS by the integrated u^2 it was below in 174 of 1385 periods, the
 *     delayed feedback's at its floor);
 *   - the checks of gb_control_check and a cancel.
 * Runs take 0.05 .. 0.5 s each (measured on a shared machine).
 */
#include <math.h>
#include <string.h>

#include "core/control.h"
#include "core/lyapunov.h"
#include "core/shooting.h"
#include "tests/test.h"

static const double X_CHAOS[3] = { 0.085788274472, 0.295258439767, 0.221746301068 };

static void spec_init(gb_control_spec *s, double gamma)
{
	memset(s, 0, sizeof *s);
	gb_model_init_paper(&s->model);
	s->model.gamma = gamma;
	s->method = &gb_stepper_dop853;
	s->ode.rtol = 1e-10;
	s->ode.atol = 1e-12;
}

static long n_effort_periods, n_effort_below; /* periods checked, with max < RMS */

/*
 * gb_control_run, and the effort of every controlled period of the run: max |u| (the
 * dense output between steps) is at least the RMS (to 1e-12 relative: a u of constant
 * magnitude has max = RMS but for the rounding of its integral).
 */
static gb_status run_ctl(const gb_control_spec *s, gb_control_result *r)
{
	gb_status rc = gb_control_run(s, NULL, NULL, r, NULL);
	long k;

	for (k = 0; rc == GB_OK && k < r->n_periods; k++) {
		n_effort_periods++;
		if (!(r->effort_max[k] >= r->effort_rms[k] * (1 - 1e-12))) {
			if (n_effort_below++ < 5)
				printf("effort below: kind %d period %ld max %.17g rms %.17g\n",
				       (int)s->strategy.kind, k, r->effort_max[k], r->effort_rms[k]);
		}
	}
	return rc;
}

/* The period-1 orbit near guess at gamma by shooting (dop853, rtol 1e-11). */
static int shoot(double gamma, const double guess[3], double x[3], double mult[3][2])
{
	gb_shooting_spec s;
	gb_shooting_result r;
	gb_status rc;

	memset(&s, 0, sizeof s);
	memset(&r, 0, sizeof r);
	gb_model_init_paper(&s.model);
	s.model.gamma = gamma;
	s.q = 1;
	memcpy(s.guess, guess, sizeof s.guess);
	s.tol = 1e-11;
	s.max_iter = 50;
	s.method = &gb_stepper_dop853;
	s.ode.rtol = 1e-11;
	s.ode.atol = 1e-12;
	rc = gb_shooting_run(&s, NULL, NULL, &r, NULL);
	if (rc == GB_OK) {
		memcpy(x, r.section, 3 * sizeof(double));
		memcpy(mult, r.mult, sizeof r.mult);
	}
	gb_shooting_result_clear(&r);
	return rc == GB_OK;
}

/* Max-norm distance with beta modulo 2 pi. */
static double dist(const double *a, const double *b)
{
	double db = remainder(a[1] - b[1], 2 * M_PI);

	return fmax(fabs(a[0] - b[0]), fmax(fabs(db), fabs(a[2] - b[2])));
}

static const double *last_section(const gb_control_result *r)
{
	return r->section_x + 3 * (r->n_section - 1);
}

static void df_spec(gb_control_spec *s, double gamma, double K, double delay_periods)
{
	double T;

	spec_init(s, gamma);
	T = gb_model_period(&s->model);
	memcpy(s->initial, X_CHAOS, sizeof s->initial);
	s->strategy.kind = GB_CONTROL_DELAYED_FEEDBACK;
	s->strategy.t_on = 20 * T;
	s->strategy.gain = K;
	s->strategy.delay = delay_periods * T;
	s->strategy.output = 2;
	s->strategy.channel = GB_CONTROL_CHANNEL_BETA;
	s->periods = 100;
}

static void test_pyragas(void)
{
	const double guess[3] = { 0.0387, 0.1508, 0.1086 };
	double upo[3], mult[3][2];
	gb_control_spec s;
	gb_control_result r, r2;
	gb_status rc;

	GB_CHECK(shoot(3.069, guess, upo, mult), "shooting the period-1 orbit at 3.069");
	GB_CHECK(mult[0][1] == 0 && mult[0][0] < -1 && fabs(mult[1][0]) < 1,
		 "a flip orbit: one real multiplier below -1 (%g)", mult[0][0]);
	df_spec(&s, 3.069, 0.03, 1.0);
	s.exponent = 1;
	rc = run_ctl(&s, &r);
	GB_CHECK(rc == GB_OK, "delayed feedback run");
	if (rc != GB_OK)
		return;
	printf("pyragas K 0.03: effort first %.3g last %.3g, distance %.3g, exponent %.5f +- "
	       "%.2g, settled at %.0f T, %lu steps, %lu delay stops\n", r.effort_rms[0],
	       r.effort_rms_last, dist(last_section(&r), upo), r.exponent, r.exponent_error,
	       r.settle_time / gb_model_period(&s.model), r.stats.accepted, r.stops_delay);
	GB_CHECK(r.effort_rms_last < 1e-8, "effort at the floor: %.3g", r.effort_rms_last);
	GB_CHECK(r.effort_rms_last < 1e-4 * r.effort_rms[0], "effort fell 1e4-fold");
	GB_CHECK(dist(last_section(&r), upo) < 1e-8, "the orbit reached is the shooting orbit");
	GB_CHECK(r.settled, "settled");
	GB_CHECK(r.has_exponent && r.exponent + 3 * r.exponent_error < 0,
		 "the delay system's exponent is negative: %g +- %g", r.exponent, r.exponent_error);
	GB_CHECK(r.stops_delay >= 100, "steps landed on t_on + k tau_d");

	s.exp_method = GB_CONTROL_EXP_TWO_TRAJ;
	rc = run_ctl(&s, &r2);
	GB_CHECK(rc == GB_OK, "two-trajectory run");
	if (rc == GB_OK) {
		double tol = 3 * hypot(r.exponent_error, r2.exponent_error);

		printf("pyragas two trajectories: %.5f +- %.2g\n", r2.exponent, r2.exponent_error);
		GB_CHECK_ABS(r2.exponent, r.exponent, tol, "two trajectories = tangent");
	}
	gb_control_result_clear(&r2);
	gb_control_result_clear(&r);

	/* tau_d off by 1e-3: not the orbit's period, the control is no longer non-invasive */
	df_spec(&s, 3.069, 0.03, 1.001);
	rc = run_ctl(&s, &r);
	GB_CHECK(rc == GB_OK, "delay off run");
	if (rc == GB_OK) {
		printf("pyragas tau_d = 1.001 T: effort last %.3g, distance %.3g\n",
		       r.effort_rms_last, dist(last_section(&r), upo));
		GB_CHECK(r.effort_rms_last > 1e-4, "a residual effort remains: %.3g",
			 r.effort_rms_last);
	}
	gb_control_result_clear(&r);
}

static void test_exponent_k0(void)
{
	const double guess[3] = { 0.0553, 0.2062, 0.1520 };
	double orb[3], mult[3][2], T;
	gb_control_spec s;
	gb_control_result r;
	gb_lyapunov_spec ls;
	gb_lyapunov_result lr;
	gb_status rc;

	GB_CHECK(shoot(3.041, guess, orb, mult), "shooting at 3.041");
	df_spec(&s, 3.041, 0.0, 1.0);
	memcpy(s.initial, orb, sizeof s.initial);
	T = gb_model_period(&s.model);
	s.strategy.t_on = 2 * T;
	s.periods = 40;
	s.exponent = 1;
	rc = run_ctl(&s, &r);
	GB_CHECK(rc == GB_OK, "K = 0 delay run");
	memset(&ls, 0, sizeof ls);
	ls.model = s.model;
	memcpy(ls.initial, orb, sizeof ls.initial);
	ls.align_periods = 22;
	ls.periods = 20;
	ls.method = s.method;
	ls.ode = s.ode;
	GB_CHECK(gb_lyapunov_run(&ls, NULL, NULL, &lr, NULL) == GB_OK, "core/lyapunov");
	if (rc == GB_OK) {
		double floq = log(hypot(mult[0][0], mult[0][1])) / T;

		printf("K = 0: delay system %.9f +- %.2g, lyapunov %.9f, ln|mu|/T %.9f\n",
		       r.exponent, r.exponent_error, lr.exponents[0], floq);
		GB_CHECK_ABS(r.exponent, lr.exponents[0], 1e-6, "K = 0: = core/lyapunov");
		GB_CHECK_ABS(r.exponent, floq, 1e-6, "K = 0: = ln|mu_1| / T");
	}
	gb_control_result_clear(&r);
}

/*
 * A constant and a periodic torque against core/lyapunov with the same torque (its
 * own tangent code and core/torque.c's m): the sign convention and the non-delay
 * tangent at once. Chaotic start at 3.069, torques 0.01 and 0.05 sin(eta tau) from
 * t_on = 20 T; 40 periods averaged after 20 of alignment (start at t_on). The constant
 * torque leaves the motion chaotic (+0.009 +- 0.003): the two runs part after some
 * periods, so they agree within 3 combined errors; the periodic torque makes it
 * periodic (-0.105277 both, errors 2e-13): checked to 1e-8.
 */
static void test_torques(void)
{
	int i;

	for (i = 0; i < 2; i++) {
		gb_control_spec s;
		gb_control_result r;
		gb_lyapunov_spec ls;
		gb_lyapunov_result lr;
		double T;
		gb_status rc;

		spec_init(&s, 3.069);
		T = gb_model_period(&s.model);
		memcpy(s.initial, X_CHAOS, sizeof s.initial);
		s.strategy.t_on = 20 * T;
		if (i == 0) {
			s.strategy.kind = GB_CONTROL_CONSTANT_TORQUE;
			s.strategy.value = 0.01;
		} else {
			s.strategy.kind = GB_CONTROL_PERIODIC_TORQUE;
			s.strategy.amplitude = 0.05;
			s.strategy.omega = s.model.eta;
			s.strategy.phase = 0.3;   /* the peaks off the stops (T / 16) */
		}
		s.periods = 60;
		s.exponent_periods = 40;
		s.exponent = 1;
		rc = run_ctl(&s, &r);
		GB_CHECK(rc == GB_OK, "torque run %d", i);
		memset(&ls, 0, sizeof ls);
		ls.model = s.model;
		memcpy(ls.initial, X_CHAOS, sizeof ls.initial);
		ls.transient_periods = 20;
		ls.align_periods = 20;
		ls.periods = 40;
		ls.renormalize = T / 16;
		ls.method = s.method;
		ls.ode = s.ode;
		ls.torque.kind = i == 0 ? GB_TORQUE_CONSTANT : GB_TORQUE_PERIODIC;
		ls.torque.amplitude = i == 0 ? 0.01 : 0.05;
		ls.torque.omega = s.model.eta;
		ls.torque.phase = i == 0 ? 0 : 0.3;
		ls.torque.t_on = 20 * T;
		GB_CHECK(gb_lyapunov_run(&ls, NULL, NULL, &lr, NULL) == GB_OK, "lyapunov %d", i);
		if (rc == GB_OK) {
			printf("torque %s: control %.6f +- %.2g, lyapunov %.6f +- %.2g\n",
			       i == 0 ? "constant 0.01" : "periodic 0.05", r.exponent,
			       r.exponent_error, lr.exponents[0], lr.error[0]);
			if (i == 0)
				GB_CHECK_ABS(r.exponent, lr.exponents[0],
					     3 * hypot(r.exponent_error, lr.error[0]),
					     "constant torque: = core/lyapunov (chaos: 3 errors)");
			else
				GB_CHECK_ABS(r.exponent, lr.exponents[0], 1e-8,
					     "periodic torque: = core/lyapunov (a stable orbit)");
			if (i == 1)
				GB_CHECK(r.exponent < -0.05, "0.05 sin(eta tau) regularises 3.069");
			{       /* the effort of m = A sin(eta tau): max A, RMS A / sqrt 2 */
				double A = i == 0 ? 0.01 : 0.05, dmax = 0, drms = 0;
				long k;

				for (k = 0; k < r.n_periods; k++) {
					dmax = fmax(dmax, fabs(r.effort_max[k] - A));
					drms = fmax(drms, fabs(r.effort_rms[k] -
							       (i == 0 ? A : A / sqrt(2))));
				}
				printf("  effort per period: max off A by %.3g, RMS off by %.3g\n",
				       dmax, drms);
				GB_CHECK(dmax <= 1e-12 && drms <= 1e-12, "effort max A, RMS A%s "
					 "(1e-12): %.3g, %.3g", i == 0 ? "" : " / sqrt 2", dmax, drms);
			}
		}
		gb_control_result_clear(&r);
	}
}

/*
 * The batched scan rows (gb_control_batch_run) against the scalar runs
 * (gb_control_run), row by row, at 3.069 from the chaotic start (t_on 20 T, 60
 * controlled periods, the exponent over the last 40): a constant torque, a periodic
 * torque at Omega = eta, a square-wave dither as a torque, and dither inside the
 * nonlinearity (sin(beta + d), 8 cycles per T), as the wave and averaged (cos(A) sin
 * beta), a few values each (the dithers' chaotic rows and periodic ones).
 * Exponents within 3 combined errors + 1e-3, and within 1e-7 where both are negative
 * beyond 3 errors (a stable orbit: the integration error); section points up to
 * switch-on within 1e-7 (the same uncontrolled trajectory on other steps: the
 * tolerance's global error, amplified by the chaos over 20 periods), and the last one
 * within 1e-7 where both exponents are negative (a stable orbit reached); the effort
 * exact (constant: |m|; dither: A, averaged 0; the scalar run's integrated RMS within
 * 1e-7 relative, its max over the step ends at most the exact max); the wave's
 * switches counted as the scalar run steps onto them; each lane the same bits run
 * alone on the baseline path (4 lanes, SSE2) as in its group on the widest path.
 */
static void test_batch_rows(void)
{
	static const double val[5][4] = { { 0, 0.005, 0.01, 0.04 }, { 0, 0.02, 0.05, 0 },
					  { 0.01, 0.05, 0, 0 }, { 0.02, 0.3, 1.2, 0 },
					  { 0.05, 0.3, 0.8, 0 } };
	static const int nv[5] = { 4, 3, 2, 3, 3 };
	int g;

	for (g = 0; g < 5; g++) {
		gb_control_spec s[4];
		gb_control_result rs[4], rb[4], r1;
		double T, dmax_tr = 0;
		gb_batch_isa used = GB_BATCH_AUTO;
		gb_error err = {0};
		gb_status rc;
		int k, n = nv[g];

		for (k = 0; k < n; k++) {
			gb_control_strategy *st = &s[k].strategy;

			spec_init(&s[k], 3.069);
			T = gb_model_period(&s[k].model);
			memcpy(s[k].initial, X_CHAOS, sizeof s[k].initial);
			st->t_on = 20 * T;
			st->kind = g == 0 ? GB_CONTROL_CONSTANT_TORQUE : g == 1
				   ? GB_CONTROL_PERIODIC_TORQUE : GB_CONTROL_DITHER;
			st->value = val[g][k];
			st->amplitude = val[g][k];
			st->omega = s[k].model.eta;
			st->frequency = 8 / T;
			st->where = g < 3 ? GB_DITHER_TORQUE : GB_DITHER_NONLINEARITY;
			st->averaged = g == 4;
			s[k].periods = 60;
			s[k].exponent_periods = 40;
			s[k].exponent = 1;
			GB_CHECK(gb_control_batch_supported(&s[k]), "group %d row %d batched", g, k);
			rc = gb_control_run(&s[k], NULL, NULL, &rs[k], NULL);
			GB_CHECK(rc == GB_OK, "scalar row %d %d", g, k);
		}
		rc = gb_control_batch_run(s, (size_t)n, GB_BATCH_AUTO, NULL, NULL, rb, &used, &err);
		GB_CHECK(rc == GB_OK, "batched group %d: %s", g, err.msg);
		if (rc != GB_OK)
			continue;
		for (k = 0; k < n; k++) {
			const gb_control_result *a = &rs[k], *b = &rb[k];
			double tol = 3 * hypot(a->exponent_error, b->exponent_error) + 1e-3;
			double dl, dr, dm;
			size_t i;

			GB_CHECK(a->n_section == b->n_section && b->has_exponent, "row %d %d: counts",
				 g, k);
			if (a->n_section != b->n_section)
				continue;
			for (i = 0; i <= 20; i++)
				dmax_tr = fmax(dmax_tr, dist(a->section_x + 3 * i, b->section_x + 3 * i));
			dl = dist(last_section(a), last_section(b));
			dr = fabs(a->effort_rms_last - b->effort_rms_last);
			dm = b->effort_max_last - a->effort_max_last;
			printf("batch row %d %d (%s): exponent scalar %.6f +- %.2g, batched %.6f +- "
			       "%.2g; last section %.2g apart; effort rms %.3g (diff %.2g), max "
			       "%.3g (batched - scalar %.2g)\n", g, k, gb_batch_isa_str(used),
			       a->exponent, a->exponent_error, b->exponent, b->exponent_error, dl,
			       b->effort_rms_last, dr, b->effort_max_last, dm);
			GB_CHECK_ABS(b->exponent, a->exponent, tol, "row %d %d: exponent", g, k);
			if (a->exponent + 3 * a->exponent_error < 0 &&
			    b->exponent + 3 * b->exponent_error < 0) {
				GB_CHECK(dl <= 1e-7, "row %d %d: last section point %g apart", g, k, dl);
				GB_CHECK_ABS(b->exponent, a->exponent, 1e-7, "row %d %d: a stable "
					     "orbit's exponent", g, k);
			}
			GB_CHECK(a->stops_switch == b->stops_switch, "row %d %d: switches %lu, "
				 "scalar %lu", g, k, b->stops_switch, a->stops_switch);
			GB_CHECK(dr <= 1e-7 * fmax(b->effort_rms_last, 1e-300) || dr == 0,
				 "row %d %d: effort rms", g, k);
			GB_CHECK(dm >= -1e-15 && dm <= 1e-3 * fabs(val[g][k]) + 1e-15,
				 "row %d %d: effort max", g, k);
			if (g == 0 || g == 3)
				GB_CHECK(fabs(b->effort_rms_last - val[g][k]) <= 1e-15 * val[g][k] &&
					 b->effort_max_last == val[g][k], "constant, dither: |m|, A");
			if (g == 4)
				GB_CHECK(b->effort_rms_last == 0 && b->effort_max_last == 0 &&
					 a->effort_max_last == 0, "averaged: no effort");
			/* the lane alone, on the baseline path: the same bits */
			rc = gb_control_batch_run(&s[k], 1, GB_BATCH_BASELINE, NULL, NULL, &r1,
						  NULL, NULL);
			GB_CHECK(rc == GB_OK && r1.exponent == b->exponent &&
				 r1.exponent_error == b->exponent_error && r1.n_section == b->n_section &&
				 memcmp(r1.section_x, b->section_x, 3 * b->n_section *
					sizeof(double)) == 0, "row %d %d: alone = in its group", g, k);
			gb_control_result_clear(&r1);
		}
		printf("batch group %d: section points up to switch-on within %.2g\n", g, dmax_tr);
		GB_CHECK(dmax_tr <= 1e-7, "group %d: sections up to switch-on", g);
		for (k = 0; k < n; k++) {
			gb_control_result_clear(&rs[k]);
			gb_control_result_clear(&rb[k]);
		}
	}
}

static void test_odd_number(void)
{
	const double guess[3] = { 0.0717, 0.2649, 0.2093 };
	const double K[] = { -0.1, -0.03, 0.01, 0.03, 0.1, 0.3 };
	double saddle[3], mult[3][2];
	size_t i;

	GB_CHECK(shoot(2.866, guess, saddle, mult), "shooting the saddle at 2.866");
	GB_CHECK(mult[0][1] == 0 && mult[0][0] > 1 && fabs(mult[1][0]) < 1 &&
		 fabs(mult[2][0]) < 1, "one real multiplier above 1 (%g): odd", mult[0][0]);
	for (i = 0; i < sizeof K / sizeof K[0]; i++) {
		gb_control_spec s;
		gb_control_result r;
		gb_status rc;

		df_spec(&s, 2.866, K[i], 1.0);
		memcpy(s.initial, saddle, sizeof s.initial);
		s.initial[2] += 1e-6;
		s.strategy.t_on = gb_model_period(&s.model);
		s.periods = 60;
		s.exponent = 1;
		rc = run_ctl(&s, &r);
		GB_CHECK(rc == GB_OK, "odd-number run K %g", K[i]);
		if (rc == GB_OK) {
			double d = dist(last_section(&r), saddle);

			printf("odd number K %g: distance %.3g, effort last %.3g, exponent %.3g +- "
			       "%.2g\n", K[i], d, r.effort_rms_last, r.exponent, r.exponent_error);
			/* left for another attractor, or still near the saddle and moving
			 * away from it: the delay system's exponent there is positive */
			GB_CHECK(d > 1e-3 || (d > 2e-6 && r.exponent - 3 * r.exponent_error > 0),
				 "K %g: not stabilised", K[i]);
		}
		gb_control_result_clear(&r);
	}
}

static void test_dither(void)
{
	const double x0[3] = { 0.100005818137, 0.332397161497, 0.253107040264 };
	const int nc[] = { 200, 400, 800, 1600 };
	double avg[3], e[4], T;
	gb_control_spec s;
	gb_control_result r;
	int i;

	spec_init(&s, 3.001);
	s.ode.rtol = 1e-12;
	T = gb_model_period(&s.model);
	memcpy(s.initial, x0, sizeof s.initial);
	s.strategy.kind = GB_CONTROL_DITHER;
	s.strategy.amplitude = 0.2;
	s.strategy.where = GB_DITHER_NONLINEARITY;
	s.strategy.averaged = 1;
	s.strategy.frequency = 1;
	s.periods = 4;
	GB_CHECK(run_ctl(&s, &r) == GB_OK, "averaged run");
	memcpy(avg, last_section(&r), sizeof avg);
	gb_control_result_clear(&r);
	s.strategy.averaged = 0;
	for (i = 0; i < 4; i++) {
		double f = nc[i] / T;

		s.strategy.frequency = f;
		GB_CHECK(run_ctl(&s, &r) == GB_OK, "dither %g", f);
		e[i] = dist(last_section(&r), avg);
		printf("dither f %.4g (%d per T): |dithered - averaged| %.3g, %lu switches\n", f,
		       nc[i], e[i], r.stops_switch);
		GB_CHECK(e[i] < 0.1 / f, "f %g: error %.3g < 0.1 / f", f, e[i]);
		GB_CHECK(r.stops_switch >= (unsigned long)(8 * nc[i] - 1), "a stop per half cycle");
		if (i > 0) {
			double order = log2(e[i - 1] / e[i]);

			GB_CHECK(order > 0.9 && order < 1.1, "order %.3g in [0.9, 1.1]", order);
		}
		gb_control_result_clear(&r);
	}
}

static void test_adaptive(void)
{
	const double guess[3] = { 0.0553, 0.2062, 0.1520 };
	double orb[3], mult[3][2];
	gb_control_spec s, u;
	gb_control_result r, ru;
	gb_status rc;

	GB_CHECK(shoot(3.041, guess, orb, mult), "shooting at 3.041");
	spec_init(&s, 3.069);
	memcpy(s.initial, X_CHAOS, sizeof s.initial);
	s.strategy.kind = GB_CONTROL_ADAPTIVE;
	s.strategy.t_on = 20 * gb_model_period(&s.model);
	s.strategy.parameter = GB_CONTROL_PARAM_GAMMA;
	s.strategy.G = GB_CONTROL_G_LINEAR;
	s.strategy.epsilon = 0.003;
	s.strategy.output = 2;
	s.strategy.target = orb[2];
	s.strategy.sampled = 1;
	s.periods = 200;
	rc = run_ctl(&s, &r);
	GB_CHECK(rc == GB_OK, "adaptive run");
	if (rc != GB_OK)
		return;
	printf("adaptive: mu* %.12f drift %.3g, distance to the orbit at 3.041 %.3g\n",
	       r.mu_star, r.mu_drift, dist(last_section(&r), orb));
	GB_CHECK_ABS(r.mu_star, 3.041, 1e-8, "mu settles to mu* = 3.041");
	GB_CHECK(fabs(r.mu_drift) < 1e-9 && r.mu_ripple == 0, "mu settled");
	GB_CHECK(dist(last_section(&r), orb) < 1e-8, "the orbit at 3.041 reached");
	/* the uncontrolled system at mu*, from where the controlled run ended */
	spec_init(&u, r.mu_star);
	memcpy(u.initial, r.end, sizeof u.initial);
	u.periods = 5;
	rc = run_ctl(&u, &ru);
	GB_CHECK(rc == GB_OK, "uncontrolled at mu*");
	if (rc == GB_OK) {
		size_t i;
		double dmax = 0;

		for (i = 0; i < ru.n_section; i++)
			dmax = fmax(dmax, dist(ru.section_x + 3 * i, last_section(&r)));
		printf("adaptive: uncontrolled at mu* stays within %.3g of the point reached\n",
		       dmax);
		GB_CHECK(dmax < 1e-8, "the uncontrolled system at mu* has the attractor reached");
	}
	gb_control_result_clear(&ru);
	gb_control_result_clear(&r);
}

/* The mean of x[o] over one period of the uncontrolled orbit from x0 at gamma: composite
 * Simpson on 2001 evenly spaced dense-output samples. */
static double orbit_mean(double gamma, const double x0[3], int o)
{
	gb_control_spec s;
	gb_control_result r;
	double sum = 0;
	size_t i, n = 2001;

	spec_init(&s, gamma);
	memcpy(s.initial, x0, sizeof s.initial);
	s.periods = 1;
	s.max_points = (long)n;
	if (run_ctl(&s, &r) != GB_OK || r.n != n)
		return NAN;
	for (i = 0; i < n; i++)
		sum += (i == 0 || i + 1 == n ? 1 : i % 2 ? 4 : 2) * r.x[3 * i + o];
	gb_control_result_clear(&r);
	return sum / (3.0 * (double)(n - 1));
}

/* The continuous law on gamma at s (the run of test_adaptive_continuous), its exponent. */
static gb_status adaptive_cont(double target, gb_control_exp_method how, gb_control_result *r)
{
	gb_control_spec s;

	spec_init(&s, 3.069);
	memcpy(s.initial, X_CHAOS, sizeof s.initial);
	s.strategy.kind = GB_CONTROL_ADAPTIVE;
	s.strategy.t_on = 20 * gb_model_period(&s.model);
	s.strategy.parameter = GB_CONTROL_PARAM_GAMMA;
	s.strategy.G = GB_CONTROL_G_LINEAR;
	s.strategy.epsilon = 0.006;
	s.strategy.output = 1;
	s.strategy.target = target;
	s.periods = 100;
	s.exponent = 1;
	s.exp_method = how;
	return run_ctl(&s, r);
}

static void test_adaptive_continuous(void)
{
	const double guess[3] = { 0.0553, 0.2062, 0.1520 };
	double orb[3], mult[3][2], ybar;
	gb_control_spec u;
	gb_control_result r, r2, ru;
	gb_status rc, rc2;

	GB_CHECK(shoot(3.041, guess, orb, mult), "shooting at 3.041");
	ybar = orbit_mean(3.041, orb, 1);
	GB_CHECK(isfinite(ybar), "the mean of beta over the orbit at 3.041");
	rc = adaptive_cont(ybar, GB_CONTROL_EXP_TANGENT, &r);
	rc2 = adaptive_cont(ybar, GB_CONTROL_EXP_TWO_TRAJ, &r2);
	GB_CHECK(rc == GB_OK && rc2 == GB_OK, "continuous adaptive runs");
	if (rc != GB_OK || rc2 != GB_OK)
		goto out;
	printf("adaptive continuous: target %.12f, mu* %.12f drift %.3g ripple %.3g, "
	       "distance to the orbit at 3.041 %.3g; exponent tangent %.8g +- %.2g, two "
	       "trajectories %.8g +- %.2g\n", ybar, r.mu_star, r.mu_drift, r.mu_ripple,
	       dist(last_section(&r), orb), r.exponent, r.exponent_error, r2.exponent,
	       r2.exponent_error);
	GB_CHECK_ABS(r.mu_star, 3.041, 1e-8, "mu settles to mu* = 3.041");
	GB_CHECK(fabs(r.mu_drift) < 1e-9 && r.mu_ripple < 1e-9, "mu settled: drift %.3g, "
		 "ripple %.3g", r.mu_drift, r.mu_ripple);
	GB_CHECK(dist(last_section(&r), orb) < 1e-8, "the orbit at 3.041 reached");
	GB_CHECK(r.has_exponent && r2.has_exponent && r.exponent < 0 &&
		 fabs(r.exponent - r2.exponent) < 3 * (r.exponent_error + r2.exponent_error),
		 "the closed loop's exponent, negative and the same by both methods");
	/* the uncontrolled system at mu*, from where the controlled run ended */
	spec_init(&u, r.mu_star);
	memcpy(u.initial, r.end, sizeof u.initial);
	u.periods = 5;
	rc = run_ctl(&u, &ru);
	GB_CHECK(rc == GB_OK, "uncontrolled at mu*");
	if (rc == GB_OK) {
		size_t i;
		double dmax = 0;

		for (i = 0; i < ru.n_section; i++)
			dmax = fmax(dmax, dist(ru.section_x + 3 * i, last_section(&r)));
		printf("adaptive continuous: uncontrolled at mu* stays within %.3g of the point "
		       "reached\n", dmax);
		GB_CHECK(dmax < 1e-8, "the uncontrolled system at mu* has the attractor reached");
	}
	gb_control_result_clear(&ru);
out:
	gb_control_result_clear(&r);
	gb_control_result_clear(&r2);
}

static void test_bang_bang(void)
{
	gb_control_spec s;
	gb_control_result r;
	gb_status rc;

	spec_init(&s, 3.069);
	memcpy(s.initial, X_CHAOS, sizeof s.initial);
	s.strategy.kind = GB_CONTROL_BANG_BANG;
	s.strategy.t_on = 20 * gb_model_period(&s.model);
	s.strategy.gain = 0.01;
	s.strategy.threshold = 1e-3;
	s.strategy.delay = gb_model_period(&s.model);
	s.strategy.output = 0;
	s.strategy.channel = GB_CONTROL_CHANNEL_ALPHA;
	s.strategy.rates = 1;
	s.periods = 100;
	rc = run_ctl(&s, &r);
	GB_CHECK(rc == GB_OK, "bang-bang run");
	if (rc == GB_OK) {
		long k, k0 = r.n_periods - r.last_periods;
		double tail = 0;

		for (k = k0; k < r.n_periods; k++)
			tail += r.switching[k];
		tail /= (double)r.last_periods;
		printf("bang-bang: switching first %.4f, last quarter %.4f, max |e| there %.6g, "
		       "%lu switches\n", r.switching[0], tail, r.e_max_last, r.stops_switch);
		GB_CHECK(tail < r.switching[0] / 3, "the switching fraction decays");
		GB_CHECK(r.e_max_last <= 1e-3 + 1e-8, "|e| within delta: %.12g", r.e_max_last);
	}
	gb_control_result_clear(&r);
}

/* The relay of test_bang_exponent at gamma 3.041: exponent and switches. */
static gb_status bang_exp(double threshold, gb_control_exp_method how, gb_control_kind kind,
			  gb_control_result *r)
{
	gb_control_spec s;
	double T;

	spec_init(&s, 3.041);
	T = gb_model_period(&s.model);
	memcpy(s.initial, X_CHAOS, sizeof s.initial);
	s.strategy.kind = kind;
	s.strategy.t_on = 20 * T;
	s.strategy.gain = 0.01;
	s.strategy.threshold = threshold;
	s.strategy.delay = 0.5 * T;
	s.strategy.output = 0;
	s.strategy.channel = GB_CONTROL_CHANNEL_ALPHA;
	s.periods = 60;
	s.exponent = 1;
	s.exp_method = how;
	return run_ctl(&s, r);
}

static void test_bang_exponent(void)
{
	gb_control_result rt, r2, rn, ru;
	gb_status rc1 = bang_exp(0.2, GB_CONTROL_EXP_TANGENT, GB_CONTROL_BANG_BANG, &rt);
	gb_status rc2 = bang_exp(0.2, GB_CONTROL_EXP_TWO_TRAJ, GB_CONTROL_BANG_BANG, &r2);
	gb_status rc3 = bang_exp(100, GB_CONTROL_EXP_TANGENT, GB_CONTROL_BANG_BANG, &rn);
	gb_status rc4 = bang_exp(100, GB_CONTROL_EXP_TANGENT, GB_CONTROL_NONE, &ru);

	GB_CHECK(rc1 == GB_OK && rc2 == GB_OK && rc3 == GB_OK && rc4 == GB_OK, "relay runs");
	if (rc1 == GB_OK && rc2 == GB_OK && rc3 == GB_OK && rc4 == GB_OK) {
		printf("relay exponent: tangent %.6g +- %.2g, two trajectories %.6g +- %.2g, "
		       "%lu switches, last switching fraction %.4f; never switching %.8g, "
		       "uncontrolled %.8g\n", rt.exponent, rt.exponent_error, r2.exponent,
		       r2.exponent_error, rt.stops_switch, rt.switching[rt.n_periods - 1],
		       rn.exponent, ru.exponent);
		GB_CHECK(rt.has_exponent && r2.has_exponent, "the relay has an exponent");
		GB_CHECK(rt.switching[rt.n_periods - 1] > 0.3 && r2.switching[r2.n_periods - 1] > 0.3,
			 "the relay switches in the measured window");
		GB_CHECK(fabs(rt.exponent - r2.exponent) < 5e-4, "saltation and two "
			 "trajectories agree: %.8g, %.8g", rt.exponent, r2.exponent);
		GB_CHECK(rt.exponent < -0.02 && r2.exponent < -0.02, "not the tangent without "
			 "the jumps (-0.011)");
		GB_CHECK(rn.stops_switch == 0 && fabs(rn.exponent - ru.exponent) < 1e-8,
			 "a relay that never switches: the uncontrolled exponent");
	}
	gb_control_result_clear(&rt);
	gb_control_result_clear(&r2);
	gb_control_result_clear(&rn);
	gb_control_result_clear(&ru);
}

static int cancel_after(double f, void *ctx)
{
	int *n = ctx;

	(void)f;
	return ++*n >= 3;
}

static void test_checks(void)
{
	gb_control_spec s;
	gb_control_result r;
	gb_error err;
	int n = 0;

	df_spec(&s, 3.069, 0.03, 1.0);
	s.strategy.memory = 1.0;
	GB_CHECK(gb_control_check(&s, &err) == GB_EINVAL && !strcmp(err.field, "strategy/memory"),
		 "R = 1 refused");
	df_spec(&s, 3.069, 0.03, 1.0);
	s.strategy.t_on = 1.5 * gb_model_period(&s.model);
	GB_CHECK(gb_control_check(&s, &err) == GB_EINVAL, "t_on not a whole period refused");
	df_spec(&s, 3.069, 0.03, 1.0);
	s.strategy.kind = GB_CONTROL_BANG_BANG;
	s.strategy.threshold = 1e-3;
	s.strategy.output = 0;
	s.strategy.channel = GB_CONTROL_CHANNEL_X3;
	GB_CHECK(gb_control_check(&s, &err) == GB_OK, "the plain relay on any channel");
	s.strategy.rates = 1;
	GB_CHECK(gb_control_check(&s, &err) == GB_EINVAL && !strcmp(err.field, "strategy/channel"),
		 "a relay channel that does not reach the output refused");
	df_spec(&s, 3.069, 0.03, 1.0);
	s.strategy.memory = 0.9;       /* 350 terms of the ETDAS sum per evaluation */
	GB_CHECK(gb_control_run(&s, cancel_after, &n, &r, &err) == GB_ECANCELED &&
		 r.section_x == NULL, "cancelled, nothing to free");
	GB_CHECK(n == 3, "stopped at the first non-zero return");
	/* the batched rows: not for a delay system; cancelled, nothing to free */
	GB_CHECK(!gb_control_batch_supported(&s), "delayed feedback: no batched rows");
	s.strategy.kind = GB_CONTROL_CONSTANT_TORQUE;
	s.strategy.value = 0.01;
	s.exponent = 1;
	s.max_points = 0;
	n = 0;
	memset(&r, 0, sizeof r);
	GB_CHECK(gb_control_batch_supported(&s) &&
		 gb_control_batch_run(&s, 1, GB_BATCH_AUTO, cancel_after, &n, &r, NULL, &err) ==
		 GB_ECANCELED && r.section_x == NULL && n == 3, "batched rows cancelled");
	/* a model torque beside the strategy's: the lane's one torque would drop it */
	s.torque.kind = GB_TORQUE_CONSTANT;
	s.torque.amplitude = 0.04;
	GB_CHECK(!gb_control_batch_supported(&s), "a model torque: no batched rows");
	/* dither inside and as a torque are not lanes of one batch */
	{
		gb_control_spec d[2];
		gb_control_result rd[2];

		s.torque.kind = GB_TORQUE_NONE;
		s.strategy.kind = GB_CONTROL_DITHER;
		s.strategy.amplitude = 0.1;
		s.strategy.frequency = 0.1;
		s.strategy.averaged = 1;
		d[0] = d[1] = s;
		d[1].strategy.where = GB_DITHER_TORQUE;
		GB_CHECK(gb_control_batch_supported(&d[0]) && gb_control_batch_supported(&d[1]) &&
			 gb_control_batch_run(d, 2, GB_BATCH_AUTO, NULL, NULL, rd, NULL, &err) ==
			 GB_EINVAL && !strcmp(err.field, "strategy"), "dither inside beside a "
			 "dither torque refused");
	}
}

/*
 * Switched on at tau = 0 (t_on_periods 0: failed with "invalid" at tau = 0, the first
 * renormalisation stop t_on + 0 dt_r being never passed), against core/lyapunov with
 * the same torque from tau = 0: the periodic torque of test_torques makes the motion
 * from the chaotic start periodic (here -0.071378, errors 3e-14): the two agree to
 * 1e-8; 16 renormalisations a period and the one at switch-on; the first period's
 * effort is the torque's (RMS A / sqrt 2).
 */
static void test_t_on_zero(void)
{
	gb_control_spec s;
	gb_control_result r;
	gb_lyapunov_spec ls;
	gb_lyapunov_result lr;
	double T;
	gb_status rc;

	spec_init(&s, 3.069);
	T = gb_model_period(&s.model);
	memcpy(s.initial, X_CHAOS, sizeof s.initial);
	s.strategy.kind = GB_CONTROL_PERIODIC_TORQUE;
	s.strategy.amplitude = 0.05;
	s.strategy.omega = s.model.eta;
	s.strategy.phase = 0.3;
	s.strategy.t_on = 0;
	s.periods = 60;
	s.exponent_periods = 40;
	s.exponent = 1;
	rc = run_ctl(&s, &r);
	GB_CHECK(rc == GB_OK, "switched on at tau = 0: runs");
	memset(&ls, 0, sizeof ls);
	ls.model = s.model;
	memcpy(ls.initial, X_CHAOS, sizeof ls.initial);
	ls.align_periods = 20;
	ls.periods = 40;
	ls.renormalize = T / 16;
	ls.method = s.method;
	ls.ode = s.ode;
	ls.torque.kind = GB_TORQUE_PERIODIC;
	ls.torque.amplitude = 0.05;
	ls.torque.omega = s.model.eta;
	ls.torque.phase = 0.3;
	GB_CHECK(gb_lyapunov_run(&ls, NULL, NULL, &lr, NULL) == GB_OK, "lyapunov from 0");
	if (rc == GB_OK) {
		printf("t_on 0: control %.9f +- %.2g, lyapunov %.9f +- %.2g\n", r.exponent,
		       r.exponent_error, lr.exponents[0], lr.error[0]);
		GB_CHECK_ABS(r.exponent, lr.exponents[0], 1e-8, "t_on 0: = core/lyapunov");
		GB_CHECK(r.n_periods == 60 && r.renormalizations == 60 * 16 + 1,
			 "t_on 0: 60 periods, 961 renormalisations (%ld)",
			 (long)r.renormalizations);
		GB_CHECK_ABS(r.effort_rms[0], 0.05 / sqrt(2), 1e-12, "t_on 0: first period's RMS");
	}
	gb_control_result_clear(&r);
}

int main(void)
{
	test_checks();
	test_pyragas();
	test_exponent_k0();
	test_torques();
	test_t_on_zero();
	test_batch_rows();
	test_odd_number();
	test_dither();
	test_adaptive();
	test_adaptive_continuous();
	test_bang_bang();
	test_bang_exponent();
	printf("effort: max < RMS in %ld of %ld controlled periods\n", n_effort_below,
	       n_effort_periods);
	GB_CHECK(n_effort_periods > 1000 && n_effort_below == 0,
		 "every period's max |u| >= its RMS");
	return gb_test_done();
}
