/*
 * test_batch_torque.c: the batched stepper (core/batch.h) and the batched Lyapunov run
 * (core/batch_tangent.h) with torques against gb_section_run and gb_lyapunov_run, lane
 * by lane (the second method is the scalar run itself).
 *
 * 8 lanes at gamma 2.9 (a period-1 orbit of the printed model: the runs do not part
 * exponentially, so lane and scalar run agree to the tolerance's global error), dop853
 * rtol 1e-10, atol 1e-12, 0 + 40 periods (every section point compared, the transient
 * included), one torque kind per batch and each lane its own amplitude (a torque sweep's
 * values):
 *   - constant m = 0.02 l from t_on = 3.7 (a stop inside a period),
 *   - periodic m = 0.05 l sin(0.31 tau + 0.4) (Omega != eta: not T-periodic),
 *   - square m = +-0.01 l, 0.7 cycles per tau unit (about 75 switches a period) from
 *     t_on = 1;
 * checks: every section point within 1e-7 of the scalar run's (measured: 1.3e-11
 * constant, 2.2e-11 periodic, 1.9e-10 square); the lanes' RHS evaluations within 1% of the scalar runs' (the same stops, each switch one more
 * evaluation, gb_ode_refresh); every path the CPU has gives the same numbers bit for
 * bit (no lane depends on another's arithmetic); a lane with amplitude 0 is the batch
 * without a torque, bit for bit; torques of two kinds in one batch are refused.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/batch.h"
#include "core/batch_tangent.h"
#include "core/lyapunov.h"
#include "core/section.h"
#include "tests/test.h"

#define L 8
#define NS 40

static void init(gb_model *m, double x0[L][3])
{
	int l;

	for (l = 0; l < L; l++) {
		gb_model_init_paper(&m[l]);
		m[l].gamma = 2.9;
		x0[l][0] = 1;
		x0[l][1] = 3;
		x0[l][2] = 0;
	}
}

static gb_status batch(const gb_model *m, double x0[L][3], const gb_torque *q,
		       gb_batch_isa isa, double *out, gb_batch_lane *ln)
{
	gb_batch_opts bo;
	gb_error err = { 0 };
	gb_status rc;

	memset(&bo, 0, sizeof bo);
	bo.rtol = 1e-10;
	bo.atol = 1e-12;
	bo.isa = isa;
	bo.lanes = ln;
	bo.torques = q;
	rc = gb_batch_section_run(m, (const double (*)[3])x0, L, 0, NS, &bo, out, NULL, &err);
	if (rc != GB_OK)
		fprintf(stderr, "batch: %s\n", err.msg);
	return rc;
}

static void check_kind(const char *what, const gb_torque *q)
{
	gb_model m[L];
	double x0[L][3], out[L * NS * 3], out2[L * NS * 3], dmax = 0, nb = 0, ns = 0;
	gb_batch_lane ln[L];
	gb_batch_isa isa;
	int l;

	init(m, x0);
	GB_CHECK(batch(m, x0, q, GB_BATCH_BASELINE, out, ln) == GB_OK, "%s: batch", what);
	for (l = 0; l < L; l++) {
		gb_section_spec s;
		gb_section_result r;
		gb_error err = { 0 };
		long k;

		memset(&s, 0, sizeof s);
		s.model = m[l];
		memcpy(s.initial, x0[l], sizeof s.initial);
		s.transient_periods = 0;
		s.sample_periods = NS;
		s.method = &gb_stepper_dop853;
		s.ode.rtol = 1e-10;
		s.ode.atol = 1e-12;
		s.torque = q[l];
		if (gb_section_run(&s, NULL, NULL, &r, &err) != GB_OK) {
			GB_CHECK(0, "%s: scalar lane %d: %s", what, l, err.msg);
			continue;
		}
		for (k = 0; k < 3 * NS; k++)
			dmax = fmax(dmax, fabs(r.x[k] - out[l * NS * 3 + k]));
		nb += (double)ln[l].nfe;
		ns += (double)r.stats.nfe;
		gb_section_result_clear(&r);
	}
	GB_CHECK(dmax <= 1e-7, "%s: lanes within 1e-7 of the scalar runs (%.3g)", what, dmax);
	GB_CHECK_REL(nb, ns, 1e-2, "%s: RHS evaluations within 1%% of the scalar runs'", what);
	printf("%s: lanes - scalar runs %.3g over %d points each; RHS evaluations %.0f, scalar "
	       "%.0f\n", what, dmax, NS, nb, ns);
	for (isa = GB_BATCH_AVX2; isa <= GB_BATCH_AVX512; isa++) {
		if (!gb_batch_isa_supported(isa))
			continue;
		GB_CHECK(batch(m, x0, q, isa, out2, NULL) == GB_OK &&
			 memcmp(out, out2, sizeof out) == 0, "%s: the %s path bit for bit", what,
			 gb_batch_isa_str(isa));
	}
}

/*
 * The batched Lyapunov run with torques against gb_lyapunov_run lane by lane: the same
 * lanes (gamma 2.9), 20 transient + 5 aligning + 40 averaged periods, rtol 1e-10; the
 * exponents within 1e-9 (a periodic orbit, or a torus under Omega != eta: the runs do
 * not part, so they agree to the integration error; measured 4e-13 .. 1.9e-12), the RHS
 * evaluations within 1%.
 */
static void check_lyapunov(const char *what, const gb_torque *q)
{
	gb_lyapunov_spec s[L];
	gb_lyapunov_result rb[L], rs;
	gb_error err = { 0 };
	double dmax = 0, nb = 0, ns = 0;
	int l, i;

	memset(s, 0, sizeof s);
	for (l = 0; l < L; l++) {
		gb_model_init_paper(&s[l].model);
		s[l].model.gamma = 2.9;
		s[l].initial[0] = 1;
		s[l].initial[1] = 3;
		s[l].transient_periods = 20;
		s[l].align_periods = 5;
		s[l].periods = 40;
		s[l].method = &gb_stepper_dop853;
		s[l].ode.rtol = 1e-10;
		s[l].ode.atol = 1e-12;
		s[l].torque = q[l];
	}
	GB_CHECK(gb_batch_lyapunov_supported(&s[0]), "%s: batched lyapunov supported", what);
	if (gb_batch_lyapunov_run(s, L, GB_BATCH_AUTO, NULL, NULL, rb, &err) != GB_OK) {
		GB_CHECK(0, "%s: batched lyapunov: %s", what, err.msg);
		return;
	}
	for (l = 0; l < L; l++) {
		if (gb_lyapunov_run(&s[l], NULL, NULL, &rs, &err) != GB_OK) {
			GB_CHECK(0, "%s: scalar lyapunov lane %d: %s", what, l, err.msg);
			continue;
		}
		for (i = 0; i < 3; i++)
			dmax = fmax(dmax, fabs(rb[l].exponents[i] - rs.exponents[i]));
		nb += (double)rb[l].stats.nfe;
		ns += (double)rs.stats.nfe;
	}
	GB_CHECK(dmax <= 1e-9, "%s: batched exponents within 1e-9 of the scalar runs' (%.3g)",
		 what, dmax);
	GB_CHECK_REL(nb, ns, 1e-2, "%s: lyapunov RHS evaluations within 1%%", what);
	printf("%s: lyapunov, batched - scalar exponents %.3g; RHS evaluations %.0f, scalar "
	       "%.0f\n", what, dmax, nb, ns);
}

int main(void)
{
	gb_torque q[L];
	gb_model m[L];
	double x0[L][3], a[L * NS * 3], b[L * NS * 3];
	gb_batch_opts bo;
	gb_error err = { 0 };
	int l;

	for (l = 0; l < L; l++)
		q[l] = (gb_torque){ .kind = GB_TORQUE_CONSTANT, .amplitude = 0.02 * l, .t_on = 3.7 };
	check_kind("constant from t_on 3.7", q);
	for (l = 0; l < L; l++)
		q[l].t_on = 300.7;     /* inside the transient of the lyapunov runs */
	check_lyapunov("constant from t_on 300.7", q);
	for (l = 0; l < L; l++)
		q[l] = (gb_torque){ .kind = GB_TORQUE_PERIODIC, .amplitude = 0.05 * l,
				    .omega = 0.31, .phase = 0.4 };
	check_kind("periodic, Omega 0.31 != eta", q);
	check_lyapunov("periodic, Omega 0.31 != eta", q);
	for (l = 0; l < L; l++)
		q[l] = (gb_torque){ .kind = GB_TORQUE_SQUARE, .amplitude = 0.01 * l,
				    .frequency = 0.7, .t_on = 1 };
	check_kind("square, 0.7 cycles per tau", q);
	check_lyapunov("square, 0.7 cycles per tau", q);

	/* amplitude 0 (constant, no t_on: no stop) is no torque, bit for bit */
	init(m, x0);
	for (l = 0; l < L; l++)
		q[l] = (gb_torque){ .kind = GB_TORQUE_CONSTANT, .amplitude = 0 };
	GB_CHECK(batch(m, x0, q, GB_BATCH_AUTO, a, NULL) == GB_OK &&
		 batch(m, x0, NULL, GB_BATCH_AUTO, b, NULL) == GB_OK &&
		 memcmp(a, b, sizeof a) == 0, "a zero torque is no torque, bit for bit");
	q[3].kind = GB_TORQUE_PERIODIC;
	q[3].omega = 1;
	memset(&bo, 0, sizeof bo);
	bo.rtol = bo.atol = 1e-8;
	bo.torques = q;
	GB_CHECK(gb_batch_section_run(m, (const double (*)[3])x0, L, 0, 2, &bo, a, NULL, &err) == GB_EINVAL &&
		 strcmp(err.field, "torque") == 0, "two kinds in one batch refused");
	return gb_test_done();
}
