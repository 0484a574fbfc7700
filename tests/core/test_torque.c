/*
 * test_torque.c: the open-loop torques of core/torque.h against closed forms and finite
 * differences, and one run of each kind through gb_simulate_run.
 *
 *   - periodic m = A sin(omega tau + phase): the value against the closed form (to 1 ulp
 *     of sin's argument), and the phase as a time shift: m_P(tau) = m_0(tau + P / omega);
 *   - its Taylor coefficients mq[j] = m^(j)(tau) / j! against the closed-form derivatives
 *     A omega^j sin(omega tau + P + j pi / 2) / j! (j = 0..8, relative 1e-13), and the
 *     first two against central differences of gb_torque_value with h = 1e-3 (error
 *     A omega^3 h^2 / 6 ~ 1e-7 for the first, A omega^4 h^2 / 12 for the second: 1e-6
 *     allowed);
 *   - constant and square: mq[0] the value, the rest 0; the square wave's pieces and
 *     switch times (t_on + k / (2 F), exact), its sign alternating from + at t_on;
 *   - gb_torque_check names torque/phase for a non-finite phase;
 *   - simulate: phase pi with amplitude A is amplitude -A with phase 0 (sin(x + pi) =
 *     -sin x to rounding, so the runs agree to the integrator's tolerance, 1e-8 over 10 T
 *     at rtol 1e-11); with k1 = 0 the momentum p = K(x2) x1 - B(x2) x3 of MODEL.md
 *     is conserved under every torque (dp/dtau = -k1 x1: the torque acts on beta
 *     only): drift <= 1e-8 over 10 T;
 *   - a square wave of 9 cycles per T at gamma 0.5, whose switch at 3 T is within
 *     rounding of the section time (checked), through simulate, section, floquet and
 *     lyapunov (gb_shooting_step: the switch taken at the stop): each runs (simulate,
 *     section and lyapunov failed there with GB_ESTEP before), and agrees with the same
 *     torque switched on 1e-9 later: section points 1e-8 (measured 8e-11), monodromy
 *     over 4 T 1e-6, exponent 1e-6.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/floquet.h"
#include "core/lyapunov.h"
#include "core/model.h"
#include "core/section.h"
#include "core/simulate.h"
#include "core/torque.h"
#include "tests/test.h"

static const double PI = 3.14159265358979323846;

static void check_periodic_value(void)
{
	gb_torque q0 = { .kind = GB_TORQUE_PERIODIC, .amplitude = 0.3, .omega = 1.7 };
	gb_torque q = q0;
	double tau, d0 = 0, dshift = 0;

	q.phase = 0.9;
	for (tau = 0; tau < 50; tau += 0.37) {
		double m = gb_torque_value(&q, 0, tau);

		d0 = fmax(d0, fabs(m - 0.3 * sin(1.7 * tau + 0.9)));
		dshift = fmax(dshift, fabs(m - gb_torque_value(&q0, 0, tau + 0.9 / 1.7)));
	}
	GB_CHECK(d0 == 0, "periodic with phase: the closed form exactly (max diff %.3g)", d0);
	/* the shifted argument differs by rounding of (tau + P/w) w: a few ulps of 85 */
	GB_CHECK(dshift <= 1e-13, "phase as a time shift (max diff %.3g)", dshift);
	GB_CHECK(gb_torque_piece(&q, 0) == 0 && gb_torque_switch_after(&q, 0) == INFINITY,
		 "periodic: one piece, no switch");
	q.t_on = 2;
	GB_CHECK(gb_torque_piece(&q, 1.5) == -1 && gb_torque_value(&q, -1, 1.5) == 0,
		 "off before t_on");
	GB_CHECK(gb_torque_switch_after(&q, -1) == 2, "switch on at t_on");
	GB_CHECK(gb_torque_value(&q, 0, 3) == 0.3 * sin(1.7 * 3 + 0.9),
		 "phase of absolute tau after t_on");
}

static void check_periodic_series(void)
{
	gb_torque q = { .kind = GB_TORQUE_PERIODIC, .amplitude = 0.3, .omega = 1.7,
			.phase = -2.2 };
	double mq[9], h = 1e-3, tau = 4.1, fact = 1, d1, d2;
	int j;

	gb_torque_series(&q, 0, tau, 8, mq);
	for (j = 0; j <= 8; j++) {
		double want;

		if (j > 0)
			fact *= j;
		want = 0.3 * pow(1.7, j) * sin(1.7 * tau - 2.2 + j * PI / 2) / fact;
		GB_CHECK_ABS(mq[j], want, 1e-13 * 0.3 * pow(1.7, j) / fact,
			     "series coefficient %d against the closed form", j);
	}
	d1 = (gb_torque_value(&q, 0, tau + h) - gb_torque_value(&q, 0, tau - h)) / (2 * h);
	d2 = (gb_torque_value(&q, 0, tau + h) - 2 * gb_torque_value(&q, 0, tau) +
	      gb_torque_value(&q, 0, tau - h)) / (h * h);
	GB_CHECK_ABS(mq[1], d1, 1e-6, "m' against a central difference (h 1e-3)");
	GB_CHECK_ABS(2 * mq[2], d2, 1e-6, "m'' against a central difference (h 1e-3)");
}

static void check_piecewise_constant(void)
{
	gb_torque c = { .kind = GB_TORQUE_CONSTANT, .amplitude = -0.04, .t_on = 1 };
	gb_torque s = { .kind = GB_TORQUE_SQUARE, .amplitude = 0.2, .frequency = 5,
			.t_on = 0.5 };
	double mq[5];
	long k;
	int j, ok = 1;

	gb_torque_series(&c, 0, 3, 4, mq);
	GB_CHECK(mq[0] == -0.04 && mq[1] == 0 && mq[4] == 0, "constant: series the value");
	gb_torque_series(&c, -1, 0.5, 4, mq);
	GB_CHECK(mq[0] == 0, "constant before t_on: 0");
	for (k = 0; k < 1000; k++) {
		double t0 = 0.5 + (double)k * 0.1, mid = t0 + 0.05;

		ok &= gb_torque_switch_after(&s, k) == 0.5 + (double)(k + 1) * 0.1;
		ok &= gb_torque_piece(&s, mid) == k;
		ok &= gb_torque_piece(&s, gb_torque_switch_after(&s, k)) == k + 1;
		ok &= gb_torque_value(&s, k, mid) == (k % 2 == 0 ? 0.2 : -0.2);
		gb_torque_series(&s, k, mid, 4, mq);
		for (j = 1; j <= 4; j++)
			ok &= mq[j] == 0;
		ok &= mq[0] == gb_torque_value(&s, k, mid);
	}
	GB_CHECK(ok, "square wave: pieces, exact switch times, alternating sign, series");
}

static void check_refusals(void)
{
	gb_torque q = { .kind = GB_TORQUE_PERIODIC, .amplitude = 0.1, .omega = 1,
			.phase = NAN };
	gb_error err = { 0 };

	GB_CHECK(gb_torque_check(&q, &err) == GB_EINVAL &&
		 strcmp(err.field, "torque/phase") == 0, "non-finite phase refused (%s)",
		 err.field);
	q.phase = 1;
	GB_CHECK(gb_torque_check(&q, &err) == GB_OK, "finite phase accepted");
}

static gb_status run(const gb_torque *q, double k1, gb_simulate_result *res)
{
	gb_simulate_spec s;
	gb_error err = { 0 };

	memset(&s, 0, sizeof s);
	memset(res, 0, sizeof *res);
	gb_model_init_paper(&s.model);
	s.model.gamma = 2.822;
	s.model.k1 = k1;
	s.initial[0] = 0.12065719425;
	s.initial[1] = 0.371906306461;
	s.initial[2] = 0.284287959965;
	s.t_end = 10 * gb_model_period(&s.model);
	s.method = &gb_stepper_dop853;
	s.ode.rtol = 1e-11;
	s.ode.atol = 1e-11;
	s.max_points = 101;
	s.torque = *q;
	return gb_simulate_run(&s, NULL, NULL, res, &err);
}

static void check_simulate(void)
{
	gb_torque a = { .kind = GB_TORQUE_PERIODIC, .amplitude = 0.05, .omega = 0.8,
			.phase = PI };
	gb_torque b = { .kind = GB_TORQUE_PERIODIC, .amplitude = -0.05, .omega = 0.8 };
	gb_torque all[3] = {
		{ .kind = GB_TORQUE_CONSTANT, .amplitude = 0.05, .t_on = 3 },
		{ .kind = GB_TORQUE_PERIODIC, .amplitude = 0.05, .omega = 0.8, .phase = 1 },
		{ .kind = GB_TORQUE_SQUARE, .amplitude = 0.05, .frequency = 3 },
	};
	gb_simulate_result ra, rb;
	double d = 0;
	size_t i;

	GB_CHECK(run(&a, 0.1, &ra) == GB_OK && run(&b, 0.1, &rb) == GB_OK,
		 "simulate with a phased torque");
	for (i = 0; i < 3 * ra.n && ra.n == rb.n; i++)
		d = fmax(d, fabs(ra.x[i] - rb.x[i]));
	GB_CHECK(ra.n == rb.n && ra.n > 0 && d <= 1e-8,
		 "phase pi = amplitude -A: max diff %.3g over 10 T", d);
	printf("phase pi against -A: %.3g\n", d);
	gb_simulate_result_clear(&ra);
	gb_simulate_result_clear(&rb);
	for (i = 0; i < 3; i++) {
		GB_CHECK(run(&all[i], 0, &ra) == GB_OK, "simulate, k1 = 0, torque kind %d",
			 (int)all[i].kind);
		GB_CHECK(ra.p.applies && ra.p.max_abs <= 1e-8,
			 "k1 = 0: momentum conserved under torque kind %d (drift %.3g)",
			 (int)all[i].kind, ra.p.max_abs);
		printf("k1 = 0, torque kind %d: momentum drift %.3g\n", (int)all[i].kind,
		       ra.p.max_abs);
		gb_simulate_result_clear(&ra);
	}
}

/*
 * A square wave of 9 cycles per T: its switch at 3 T (the end of piece 53, t_on + 54 half
 * periods) is within rounding of the section time 3 T but not equal (checked here):
 * stopping at both left a step of one ulp (GB_ESTEP at tau = 3 T in simulate, before
 * gb_shooting_step). Each loop (simulate, section, floquet, lyapunov) runs through it,
 * against the same torque switched on 1e-9 later (every switch then a stop of its own,
 * the answer moved by about 1e-9 amplitude).
 */
static void check_switch_at_stop(void)
{
	gb_model m;
	gb_torque q = { .kind = GB_TORQUE_SQUARE, .amplitude = 0.05 }, qr;
	gb_ode_opts o = { .rtol = 1e-11, .atol = 1e-12 };
	const double x0[3] = { 0.1, 0.3, -0.1 };
	double T, d = 0, ts;
	int i, k;

	gb_model_init_paper(&m);
	m.gamma = 0.5;
	T = gb_model_period(&m);
	q.frequency = 9.0 / T;
	qr = q;
	qr.t_on = 1e-9;
	ts = gb_torque_switch_after(&q, 53);
	GB_CHECK(ts != 3 * T && fabs(ts - 3 * T) <= 1e-12 * T, "the switch %.17g is within "
		 "rounding of 3 T = %.17g", ts, 3 * T);
	{       /* simulate */
		gb_simulate_spec s;
		gb_simulate_result r[2];
		gb_error err = { 0 };
		gb_status rc[2];

		for (k = 0; k < 2; k++) {
			memset(&s, 0, sizeof s);
			memset(&r[k], 0, sizeof r[k]);
			s.model = m;
			memcpy(s.initial, x0, sizeof s.initial);
			s.t_end = 10 * T;
			s.max_points = 2;
			s.method = &gb_stepper_dop853;
			s.ode = o;
			s.torque = k == 0 ? q : qr;
			rc[k] = gb_simulate_run(&s, NULL, NULL, &r[k], &err);
		}
		GB_CHECK(rc[0] == GB_OK && rc[1] == GB_OK, "simulate through the switch at 3 T: "
			 "%s", err.msg);
		if (rc[0] == GB_OK && rc[1] == GB_OK) {
			for (i = 0; i < 3 * (int)r[0].n_section && r[0].n_section == r[1].n_section;
			     i++)
				d = fmax(d, fabs(r[0].section_x[i] - r[1].section_x[i]));
			printf("switch at a stop: simulate %lu switches, section points %.3g from "
			       "the shifted torque's\n", r[0].switches, d);
			GB_CHECK(r[0].n_section == 11 && d <= 1e-8 && r[0].switches >= 179,
				 "simulate: 11 section points within 1e-8 of the shifted torque's "
				 "(%.3g), %lu switches", d, r[0].switches);
		}
		{       /* section: the same points */
			gb_section_spec ss;
			gb_section_result sr;
			double ds = 0;

			memset(&ss, 0, sizeof ss);
			memset(&sr, 0, sizeof sr);
			ss.model = m;
			memcpy(ss.initial, x0, sizeof ss.initial);
			ss.transient_periods = 0;
			ss.sample_periods = 11;
			ss.method = &gb_stepper_dop853;
			ss.ode = o;
			ss.torque = q;
			GB_CHECK(gb_section_run(&ss, NULL, NULL, &sr, &err) == GB_OK,
				 "section through the switch at 3 T: %s", err.msg);
			for (i = 0; i < 3 * (int)sr.n && rc[1] == GB_OK &&
			     sr.n == (long)r[1].n_section; i++)
				ds = fmax(ds, fabs(sr.x[i] - r[1].section_x[i]));
			GB_CHECK(sr.n == 11 && ds <= 1e-8, "section: the shifted torque's points "
				 "(%.3g)", ds);
			gb_section_result_clear(&sr);
		}
		for (k = 0; k < 2; k++)
			gb_simulate_result_clear(&r[k]);
	}
	{       /* floquet over 4 T */
		gb_floquet_result f[2];
		gb_error err = { 0 };
		gb_status rc0 = gb_floquet_run(&m, &q, x0, 0, 4 * T, &gb_stepper_dop853, &o,
					       &f[0], &err);
		gb_status rc1 = gb_floquet_run(&m, &qr, x0, 0, 4 * T, &gb_stepper_dop853, &o,
					       &f[1], &err);

		d = 0;
		for (i = 0; i < 9; i++)
			d = fmax(d, fabs(f[0].monodromy[i] - f[1].monodromy[i]));
		GB_CHECK(rc0 == GB_OK && rc1 == GB_OK && d <= 1e-6, "floquet through the "
			 "switch at 3 T: monodromy within 1e-6 of the shifted torque's (%.3g)", d);
	}
	{       /* lyapunov, QR every T / 32: 3 T is a QR time */
		gb_lyapunov_spec ls;
		gb_lyapunov_result lr[2];
		gb_error err = { 0 };
		gb_status rc[2];

		for (k = 0; k < 2; k++) {
			memset(&ls, 0, sizeof ls);
			ls.model = m;
			memcpy(ls.initial, x0, sizeof ls.initial);
			ls.periods = 10;
			ls.method = &gb_stepper_dop853;
			ls.ode = o;
			ls.torque = k == 0 ? q : qr;
			rc[k] = gb_lyapunov_run(&ls, NULL, NULL, &lr[k], &err);
		}
		GB_CHECK(rc[0] == GB_OK && rc[1] == GB_OK &&
			 fabs(lr[0].exponents[0] - lr[1].exponents[0]) <= 1e-6,
			 "lyapunov through the switch at 3 T: %.9g against %.9g", lr[0].exponents[0],
			 lr[1].exponents[0]);
	}
}

int main(void)
{
	check_periodic_value();
	check_periodic_series();
	check_piecewise_constant();
	check_refusals();
	check_simulate();
	check_switch_at_stop();
	return gb_test_done();
}
