/*
 * test_variational.c: the tangent dynamics.
 *   - Phi(T) and dx/dgamma against finite differences of the flow map over one forcing
 *     period, both with RK4 on the same fixed steps (h = T/20000): the tangent of an RK
 *     scheme is the scheme applied to the variational equations, so they differ only by
 *     the difference quotient's error. Rounding over 20000 steps leaves ~1e-12 of noise
 *     in the flow (measured), so central differences at delta = 2e-4 and 1e-4 combined
 *     by Richardson extrapolation (error O(delta^4) + 1e-8 noise): tolerance 1e-6
 *     relative (measured ~1e-8). With adaptive dop853 (rtol 1e-13) the tangent agrees with
 *     the RK4 one to 1e-6 (different steps, different discretisation error).
 *   - Liouville's formula over 5 tau (before the contraction makes det Phi tiny):
 *     det Phi = exp(integral of trace J), the integral by Simpson's rule on the dense
 *     output (64 panels a step), tolerance 1e-8 relative.
 */
#include <math.h>
#include <string.h>

#include "core/variational.h"
#include "tests/test.h"

static int model_rhs(double t, const double *x, double *dx, void *p)
{
	gb_model_rhs(p, t, x, 0, dx);
	return 0;
}

static void flow(gb_model *m, const double x0[3], double t1, double out[3])
{
	gb_ode_system sys = { model_rhs, 3, m, NULL, NULL };
	gb_ode_opts o = { .h = t1 / 20000 };
	gb_ode *ode = gb_ode_new(&gb_stepper_rk4, &sys, &o, NULL);

	gb_ode_reset(ode, 0, x0);
	while (gb_ode_t(ode) < t1)
		if (gb_ode_step(ode, t1) != GB_OK)
			break;
	memcpy(out, gb_ode_x(ode), 3 * sizeof *out);
	gb_ode_free(ode);
}

/* Integrate the packed system to t1; also the integral of trace J by the trapezoid rule
 * on the steps' dense output (fine sub-sampling). */
static void tangent(gb_variational *v, const gb_stepper_type *type, const double x0[3],
		    double t1, double *y, double *trint)
{
	gb_ode_system sys = gb_variational_system(v);
	gb_ode_opts o = { .rtol = 1e-13, .atol = 1e-15, .h = t1 / 20000 };
	gb_ode *ode = gb_ode_new(type, &sys, &o, NULL);
	double y0[15];

	gb_variational_init(v, x0, y0);
	gb_ode_reset(ode, 0, y0);
	*trint = 0;
	while (gb_ode_t(ode) < t1) {
		double ta, tb;
		int k;

		if (gb_ode_step(ode, t1) != GB_OK)
			break;
		ta = gb_ode_t_prev(ode);
		tb = gb_ode_t(ode);
		for (k = 0; k < 64; k++) {   /* Simpson on 64 panels of the step */
			double s0 = ta + (tb - ta) * k / 64, s2 = ta + (tb - ta) * (k + 1) / 64;
			double s1 = 0.5 * (s0 + s2), tr[3], yy[15], J[9];
			int q;

			for (q = 0; q < 3; q++) {
				double ss = q == 0 ? s0 : q == 1 ? s1 : s2;

				gb_ode_dense(ode, ss, yy);
				gb_model_jacobian(v->model, ss, yy, 0, J, NULL);
				tr[q] = J[0] + J[4] + J[8];
			}
			*trint += (s2 - s0) / 6 * (tr[0] + 4 * tr[1] + tr[2]);
		}
	}
	memcpy(y, gb_ode_x(ode), sys.dim * sizeof *y);
	gb_ode_free(ode);
}

int main(void)
{
	gb_model m;
	gb_variational v = { &m, NULL, 0, 1, 0, { 0, 0, 0, 1, 0 } };
	double x0[3] = { 1, 3, 0 }, y[15], y8[15], T, d = 1e-4, trint, det;
	int i, j;

	gb_model_init_paper(&m);
	T = gb_model_period(&m);
	tangent(&v, &gb_stepper_rk4, x0, T, y, &trint);
	tangent(&v, &gb_stepper_dop853, x0, T, y8, &trint);
	for (i = 3; i < 15; i++)
		GB_CHECK_ABS(y8[i], y[i], 1e-6 * (1 + fabs(y[i])), "dop853 tangent entry %d", i);
	for (j = 0; j <= 3; j++) {       /* j = 3: d/dgamma */
		double fd[2][3];
		int q;

		for (q = 0; q < 2; q++) {
			double dq = q == 0 ? 2 * d : d, xp[3], xm[3], fp[3], fm[3];
			gb_model mp = m, mm = m;

			memcpy(xp, x0, sizeof xp);
			memcpy(xm, x0, sizeof xm);
			if (j < 3) {
				xp[j] += dq;
				xm[j] -= dq;
			} else {
				mp.gamma += dq;
				mm.gamma -= dq;
			}
			flow(&mp, xp, T, fp);
			flow(&mm, xm, T, fm);
			for (i = 0; i < 3; i++)
				fd[q][i] = (fp[i] - fm[i]) / (2 * dq);
		}
		for (i = 0; i < 3; i++) {
			double want = (4 * fd[1][i] - fd[0][i]) / 3;
			double got = j < 3 ? y[3 + 3 * i + j] : y[12 + i];

			GB_CHECK_ABS(got, want, 1e-6 * (1 + fabs(want)), "tangent d x%d / d %s", i + 1,
				     j < 3 ? (j == 0 ? "x1" : j == 1 ? "x2" : "x3") : "gamma");
		}
	}
	tangent(&v, &gb_stepper_dop853, x0, 5.0, y, &trint);
	det = y[3] * (y[7] * y[11] - y[8] * y[10]) - y[4] * (y[6] * y[11] - y[8] * y[9]) +
	      y[5] * (y[6] * y[10] - y[7] * y[9]);
	printf("det Phi(5) = %.12g, exp(int trace J) = %.12g\n", det, exp(trint));
	GB_CHECK_REL(det, exp(trint), 1e-8, "Liouville's formula");
	return gb_test_done();
}
