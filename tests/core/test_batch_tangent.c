/*
 * test_batch_tangent.c: the batched Lyapunov run (core/batch_tangent.h) against the
 * scalar gb_lyapunov_run, lane by lane, at the same spec (dop853, rtol 1e-8, atol 1e-10,
 * 100 transient, 10 aligning and 300 averaged periods):
 *   - 8 lanes: gamma 2.9 (a stable rotating 1T orbit), 2.65, 2.7, 2.75, 2.95, 3.0
 *     (regular from (1, 3, 0): block errors of 1e-11 and below) and 2.6, 2.8 (chaotic).
 *     On the regular lanes the runs follow the same orbit and agree to the integration
 *     error: each exponent within 1e-7 of the scalar one (measured below 1e-10, the
 *     printed digits), with errors below 1e-7 on both. On chaos the trajectories
 *     part once the ulp-level differences of the sines have grown, so the reference is
 *     statistical: every exponent within 4 combined standard errors
 *     (sqrt(e_batch^2 + e_scalar^2)) plus 1e-6;
 *   - every lane's RHS evaluations within 0.5 % of the scalar run's (the same
 *     controller, its powers by the vector log and exp: steps differ in the last bits);
 *   - invariant on every lane: the sum of the exponents equals the mean divergence
 *     trace J integrated separately, within 1e-6 (the QR logarithms add up to the log
 *     of the volume growth, so only rounding and the tolerance part them);
 *   - a lane's numbers do not depend on its group: the first 3 lanes alone, the 8 in
 *     one call and every path the CPU has (baseline 4 lanes, AVX2 4, AVX-512 8) give
 *     bitwise the same results (what makes a sweep's results independent of its
 *     workers);
 *   - the field with the control kind's dither inside the gravity term
 *     (gb_batch_lyapunov_field, sin(beta) -> sin(beta + d)), at 3 states, on both
 *     pieces of the wave, averaged (cos(A) sin beta) and before the wave starts: x'
 *     equals the plain model's (gb_model_rhs_g) under the torque g (sin beta -
 *     sin(beta + d)) that moves its gravity term there, within 1e-13 (1 + |x'|); the
 *     Jacobian's rows (Phi = I) equal central differences of x' (step 1e-6: error
 *     ~1e-11) within 1e-8 (1 + |J|), the trace its diagonal's sum;
 *   - a progress callback that returns nonzero cancels (GB_ECANCELED), in the
 *     transient and in the tangent part; an unsupported spec (torques of two kinds in
 *     one batch, a method other than dop853) is GB_EINVAL (torques themselves:
 *     test_batch_torque.c).
 */
#include <math.h>
#include <string.h>

#include "core/batch_tangent.h"
#include "tests/test.h"

#define NL 8

static const double gammas[NL] = { 2.9, 2.6, 2.95, 2.65, 3.0, 2.7, 2.75, 2.8 };
static const int regular[NL] = { 1, 0, 1, 1, 1, 1, 1, 0 };

static void spec_init(gb_lyapunov_spec *s, double gamma)
{
	memset(s, 0, sizeof *s);
	gb_model_init_paper(&s->model);
	s->model.gamma = gamma;
	s->initial[0] = 1;
	s->initial[1] = 3;
	s->transient_periods = 100;
	s->align_periods = 10;
	s->periods = 300;
	s->method = &gb_stepper_dop853;
	s->ode.rtol = 1e-8;
	s->ode.atol = 1e-10;
}

static int same(const gb_lyapunov_result *a, const gb_lyapunov_result *b)
{
	return memcmp(a->exponents, b->exponents, sizeof a->exponents) == 0 &&
	       memcmp(a->error, b->error, sizeof a->error) == 0 &&
	       memcmp(a->bias, b->bias, sizeof a->bias) == 0 &&
	       memcmp(a->end, b->end, sizeof a->end) == 0 && a->divergence == b->divergence;
}

static int cancel_after;

static int cancel_cb(double f, void *ctx)
{
	(void)f;
	(void)ctx;
	return --cancel_after < 0;
}

/* The dithered field against the plain model and its Jacobian against differences. */
static void test_dither_field(void)
{
	static const double X[3][3] = { { 0.1, 0.3, 0.2 }, { -0.4, 2.5, 0.7 },
					{ 0.9, -1.2, -0.3 } };
	gb_lyapunov_spec s;
	double T, worst_f = 0, worst_j = 0;
	int c, k, i, j;

	spec_init(&s, 3.069);
	s.transient_periods = 2;
	T = gb_model_period(&s.model);
	for (c = 0; c < 4; c++) {
		/* piece 0 (d = +A), piece 1 (-A), averaged, before the wave's start */
		gb_batch_dither d = { c == 2 ? 0.7 : 0.3, 3 / T, c == 2 };
		double tau = c == 0 ? 2 * T + 0.05 * T : c == 1 ? 2 * T + 0.25 * T
			     : c == 2 ? 2.6 * T : 0.5 * T;
		double dd = c == 0 ? 0.3 : c == 1 ? -0.3 : 0;
		double g = 1 + s.model.gamma * sin(s.model.eta * tau);

		for (k = 0; k < 3; k++) {
			double y[13] = { 0 }, dy[13], ref[3], yp[13], ym[13], fp[13], fm[13];
			double sb = sin(X[k][1]), sd;

			memcpy(y, X[k], sizeof X[k]);
			y[3] = y[7] = y[11] = 1;
			gb_batch_lyapunov_field(&s, &d, tau, y, dy);
			/* the gravity term J11 g sin(beta + d) as the plain model's with the
			 * torque m that makes up the difference: sin(beta) - m / g */
			sd = c == 2 ? cos(0.7) * sb : c == 3 ? sb : sin(X[k][1] + dd);
			gb_model_rhs_g(&s.model, g, X[k], g * (sb - sd), ref);
			for (i = 0; i < 3; i++) {
				double e = fabs(dy[i] - ref[i]) / (1 + fabs(ref[i]));

				worst_f = fmax(worst_f, e);
				GB_CHECK(e <= 1e-13, "dither case %d state %d: x'%d %.17g, model %.17g",
					 c, k, i, dy[i], ref[i]);
			}
			for (j = 0; j < 3; j++) {
				double h = 1e-6 * (1 + fabs(X[k][j]));

				memcpy(yp, y, sizeof y);
				memcpy(ym, y, sizeof y);
				yp[j] += h;
				ym[j] -= h;
				gb_batch_lyapunov_field(&s, &d, tau, yp, fp);
				gb_batch_lyapunov_field(&s, &d, tau, ym, fm);
				for (i = 0; i < 3; i++) {
					double fd = (fp[i] - fm[i]) / (2 * h), Jij = dy[3 + 3 * i + j];
					double e = fabs(Jij - fd) / (1 + fabs(fd));

					worst_j = fmax(worst_j, e);
					GB_CHECK(e <= 1e-8, "dither case %d state %d: J%d%d %.12g, "
						 "difference %.12g", c, k, i, j, Jij, fd);
				}
			}
			GB_CHECK(dy[12] == dy[3] + dy[11], "case %d state %d: trace", c, k);
		}
	}
	printf("dither field: x' off the model's by %.2g, J off the differences by %.2g "
	       "(relative)\n", worst_f, worst_j);
}

int main(void)
{
	gb_lyapunov_spec s[NL];
	gb_lyapunov_result rb[NL], rs[NL], r3[3], rp[NL];
	gb_error err;
	gb_batch_isa paths[3] = { GB_BATCH_BASELINE, GB_BATCH_AVX2, GB_BATCH_AVX512 };
	int l, i, k;

	test_dither_field();
	for (l = 0; l < NL; l++)
		spec_init(&s[l], gammas[l]);
	GB_CHECK(gb_batch_lyapunov_run(s, NL, GB_BATCH_AUTO, NULL, NULL, rb, &err) == GB_OK,
		 "batch: %s", err.msg);
	for (l = 0; l < NL; l++) {
		GB_CHECK(gb_lyapunov_run(&s[l], NULL, NULL, &rs[l], &err) == GB_OK, "scalar: %s",
			 err.msg);
		printf("gamma %.2f batch %+.10f %+.10f %+.10f (err %.1e %.1e %.1e) scalar %+.10f "
		       "%+.10f %+.10f (err %.1e %.1e %.1e) evals %lu / %lu\n", gammas[l],
		       rb[l].exponents[0], rb[l].exponents[1], rb[l].exponents[2],
		       rb[l].error[0], rb[l].error[1], rb[l].error[2], rs[l].exponents[0],
		       rs[l].exponents[1], rs[l].exponents[2], rs[l].error[0], rs[l].error[1],
		       rs[l].error[2], rb[l].stats.nfe, rs[l].stats.nfe);
		for (i = 0; i < 3; i++) {
			double tol = regular[l] ? 1e-7
				     : 4 * hypot(rb[l].error[i], rs[l].error[i]) + 1e-6;

			GB_CHECK_ABS(rb[l].exponents[i], rs[l].exponents[i], tol,
				     "gamma %.2f exponent %d against the scalar run", gammas[l], i);
			if (regular[l]) {
				GB_CHECK(rb[l].error[i] < 1e-7 && rs[l].error[i] < 1e-7,
					 "gamma %.2f: regular, errors %.1e %.1e", gammas[l],
					 rb[l].error[i], rs[l].error[i]);
			}
		}
		GB_CHECK_ABS(rb[l].sum, rb[l].divergence, 1e-6, "gamma %.2f sum rule", gammas[l]);
		/* the vector controller takes gb_ode's steps up to rounding (measured within
		 * 2.5e-4 of the scalar run's RHS evaluations on the regular lanes, 1.5e-3 on
		 * chaos): a controller that drifted from gb_ode's would part by per cents */
		GB_CHECK_REL((double)rb[l].stats.nfe, (double)rs[l].stats.nfe, 5e-3,
			     "gamma %.2f RHS evaluations against the scalar run", gammas[l]);
		GB_CHECK(rb[l].blocks == rs[l].blocks && rb[l].renormalize == rs[l].renormalize,
			 "gamma %.2f blocks and interval", gammas[l]);
	}
	/* the grouping and the path do not change a lane's numbers */
	GB_CHECK(gb_batch_lyapunov_run(s, 3, GB_BATCH_AUTO, NULL, NULL, r3, &err) == GB_OK,
		 "batch of 3: %s", err.msg);
	for (l = 0; l < 3; l++)
		GB_CHECK(same(&r3[l], &rb[l]), "lane %d alone and in a group of 8", l);
	for (k = 0; k < 3; k++) {
		if (!gb_batch_isa_supported(paths[k]))
			continue;
		GB_CHECK(gb_batch_lyapunov_run(s, NL, paths[k], NULL, NULL, rp, &err) == GB_OK,
			 "path %s: %s", gb_batch_isa_str(paths[k]), err.msg);
		for (l = 0; l < NL; l++)
			GB_CHECK(same(&rp[l], &rb[l]), "lane %d on path %s", l,
				 gb_batch_isa_str(paths[k]));
	}
	/* cancel: at once (in the transient) and later (in the tangent part) */
	cancel_after = 0;
	GB_CHECK(gb_batch_lyapunov_run(s, NL, GB_BATCH_AUTO, cancel_cb, NULL, rp, &err) ==
		 GB_ECANCELED, "cancel in the transient");
	cancel_after = 6;
	GB_CHECK(gb_batch_lyapunov_run(s, NL, GB_BATCH_AUTO, cancel_cb, NULL, rp, &err) ==
		 GB_ECANCELED, "cancel in the tangent runs");
	/* unsupported */
	s[1].torque.kind = GB_TORQUE_CONSTANT;
	GB_CHECK(gb_batch_lyapunov_run(s, 2, GB_BATCH_AUTO, NULL, NULL, rp, &err) == GB_EINVAL,
		 "torques of two kinds (none and constant)");
	s[1].torque.kind = GB_TORQUE_NONE;
	s[0].method = &gb_stepper_dopri5;
	GB_CHECK(gb_batch_lyapunov_run(s, 2, GB_BATCH_AUTO, NULL, NULL, rp, &err) == GB_EINVAL,
		 "dopri5");
	return gb_test_done();
}
