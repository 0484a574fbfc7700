/*
 * test_model.c: the model against MODEL.md. References: the closed forms of MODEL.md
 * (linearisations at the equilibria, A_min, principal moments of the paper's body), central
 * finite differences for the Jacobian, and physically invalid bodies that must be refused.
 */
#include <math.h>
#include <string.h>

#include "core/model.h"
#include "tests/test.h"

static void check_paper_values(void)
{
	gb_model m;
	double pm[3];
	gb_error err;

	gb_model_init_paper(&m);
	GB_CHECK(gb_model_check(&m, &err) == GB_OK, "paper's body accepted: %s", err.msg);
	/* MODEL.md: principal moments 0.1316, 0.4792, 0.5091 and min A 0.0669 (4 digits). */
	GB_CHECK(gb_model_principal_moments(&m, pm) == GB_OK, "principal moments");
	GB_CHECK_ABS(pm[0], 0.1316, 5e-5, "principal moment 1");
	GB_CHECK_ABS(pm[1], 0.4792, 5e-5, "principal moment 2");
	GB_CHECK_ABS(pm[2], 0.5091, 5e-5, "principal moment 3");
	GB_CHECK_ABS(gb_model_A_min(&m), 0.0669, 5e-5, "min A");
	/* The trace is invariant: sum of moments = J11 + J22 + J33 to rounding. */
	GB_CHECK_REL(pm[0] + pm[1] + pm[2], 0.4 + 0.37 + 0.35, 1e-14, "trace");
	/* A_min against a dense scan of A(beta): the closed form is the minimum (1e-12). */
	{
		double amin = INFINITY;
		int i;

		for (i = 0; i < 200000; i++) {
			gb_beta_fns b;

			gb_model_beta_fns(&m, 2 * M_PI * i / 200000.0, &b);
			amin = fmin(amin, b.A);
		}
		GB_CHECK(gb_model_A_min(&m) <= amin + 1e-15, "closed-form A_min below the scan");
		GB_CHECK_ABS(gb_model_A_min(&m), amin, 1e-9, "A_min against a scan of 2e5 points");
	}
	GB_CHECK_REL(gb_model_period(&m), 2 * M_PI / 0.12, 1e-15, "T = 2 pi / eta");
}

static void check_invalid(void)
{
	gb_model m;
	gb_error err;

	gb_model_init_paper(&m);
	m.J11 = 0.01;     /* J11 J22 < J12^2: not positive definite */
	GB_CHECK(gb_model_check(&m, &err) == GB_EINVAL && strcmp(err.field, "model") == 0,
		 "non-positive-definite inertia refused (%s)", err.msg);
	gb_model_init_paper(&m);
	m.J12 = m.J13 = m.J23 = 0;
	m.J11 = 1.0; m.J22 = 0.3; m.J33 = 0.3;   /* diagonal 1 > 0.3 + 0.3 */
	GB_CHECK(gb_model_check(&m, &err) == GB_EINVAL && strstr(err.msg, "triangle"),
		 "triangle inequality violation refused (%s)", err.msg);
	gb_model_init_paper(&m);
	m.k1 = -0.1;
	GB_CHECK(gb_model_check(&m, &err) == GB_EINVAL && strcmp(err.field, "model/k1") == 0,
		 "negative damping refused");
	gb_model_init_paper(&m);
	m.eta = 0;
	GB_CHECK(gb_model_check(&m, &err) == GB_EINVAL && strcmp(err.field, "model/eta") == 0,
		 "eta = 0 refused");
	gb_model_init_paper(&m);
	m.gamma = NAN;
	GB_CHECK(gb_model_check(&m, &err) == GB_EINVAL && strcmp(err.field, "model/gamma") == 0,
		 "NaN refused");
	gb_model_init_paper(&m);
	m.J33 = -0.35;
	GB_CHECK(gb_model_check(&m, &err) == GB_EINVAL, "negative moment refused");
	/* A thin rod along x1: nearly singular but valid (moments 0.002, 1, 1.002). */
	gb_model_init_paper(&m);
	m.J12 = m.J13 = m.J23 = 0;
	m.J11 = 0.002; m.J22 = 1.0; m.J33 = 1.0;
	GB_CHECK(gb_model_check(&m, &err) == GB_OK, "near-singular but valid body accepted");
}

/* MODEL.md's linearisations, with a = 1 / (J11 J33 - J13^2), m g0 h = J11. */
static void check_linearisation(void)
{
	gb_model m;
	double x[3], jac[9], want[9], a;
	int e, i;

	gb_model_init_paper(&m);
	m.gamma = 0;  /* unforced */
	a = 1 / (m.J11 * m.J33 - m.J13 * m.J13);
	for (e = 0; e < GB_MODEL_NEQUILIBRIA; e++) {
		double s = (e == 1) ? 1 : -1;   /* beta = pi: +; beta = 0: signs of section 3 */
		double dx[3];

		gb_model_equilibrium(e, x);
		gb_model_rhs(&m, 0.7, x, 0, dx);
		GB_CHECK(fabs(dx[0]) + fabs(dx[1]) + fabs(dx[2]) < 1e-15, "equilibrium %d is one", e);
		gb_model_jacobian(&m, 0.0, x, 0, jac, NULL);
		if (e == 1) {
			double w[9] = {
				-a * m.J11 * m.k1, a * m.J13 * m.J11, a * m.J13 * m.k2,
				0, 0, 1,
				a * m.J13 * m.k1, -a * m.J33 * m.J11, -a * m.J33 * m.k2
			};
			memcpy(want, w, sizeof w);
		} else {
			double w[9] = {
				-a * m.J11 * m.k1, a * m.J13 * m.J11, -a * m.J13 * m.k2,
				0, 0, 1,
				-a * m.J13 * m.k1, a * m.J33 * m.J11, -a * m.J33 * m.k2
			};
			memcpy(want, w, sizeof w);
		}
		(void)s;
		for (i = 0; i < 9; i++)
			GB_CHECK_ABS(jac[i], want[i], 1e-13 * (1 + fabs(want[i])),
				     "equilibrium %d: linearisation entry %d", e, i);
	}
}

/* Jacobian and d/dgamma against central differences (h = 1e-6: error ~ 1e-11). */
static void check_jacobian_fd(void)
{
	gb_model m;
	const double pts[4][4] = {
		{ 1.0, 3.0, 0.0, 0.3 }, { -0.7, 1.2, 2.1, 11.0 }, { 2.5, -4.0, -1.3, 40.0 },
		{ 0.1, 0.5, 0.9, 77.7 }
	};
	int p, i, j;

	gb_model_init_paper(&m);
	for (p = 0; p < 4; p++) {
		double jac[9], dg[3], x[3], xp[3], xm[3], fp[3], fm[3], h = 1e-6;
		double tau = pts[p][3];

		memcpy(x, pts[p], sizeof x);
		gb_model_jacobian(&m, tau, x, 0.05, jac, dg);
		for (j = 0; j < 3; j++) {
			memcpy(xp, x, sizeof x);
			memcpy(xm, x, sizeof x);
			xp[j] += h;
			xm[j] -= h;
			gb_model_rhs(&m, tau, xp, 0.05, fp);
			gb_model_rhs(&m, tau, xm, 0.05, fm);
			for (i = 0; i < 3; i++)
				GB_CHECK_ABS(jac[3 * i + j], (fp[i] - fm[i]) / (2 * h),
					     1e-7 * (1 + fabs(jac[3 * i + j])),
					     "point %d: df%d/dx%d", p, i + 1, j + 1);
		}
		{
			gb_model mp = m, mm = m;

			mp.gamma += h;
			mm.gamma -= h;
			gb_model_rhs(&mp, tau, x, 0.05, fp);
			gb_model_rhs(&mm, tau, x, 0.05, fm);
			for (i = 0; i < 3; i++)
				GB_CHECK_ABS(dg[i], (fp[i] - fm[i]) / (2 * h), 1e-7 * (1 + fabs(dg[i])),
					     "point %d: df%d/dgamma", p, i + 1);
		}
	}
}

/*
 * The RHS against the Lagrangian: the mass matrix [[K, -B], [-B, J11]] times
 * (alpha_ddot, beta_ddot) must equal the generalized forces of eqs. 6-7 (MODEL.md form).
 */
static void check_rhs_lagrange(void)
{
	gb_model m;
	double x[3] = { 0.8, 2.2, -1.1 }, dx[3], tau = 5.0, mt = 0.03;
	gb_beta_fns b;
	double g, Qa, Qb;

	gb_model_init_paper(&m);
	gb_model_rhs(&m, tau, x, mt, dx);
	gb_model_beta_fns(&m, x[1], &b);
	g = 1 + m.gamma * sin(m.eta * tau);
	/* eq. 6: K a'' - B b'' + Z a' b' - J b'^2 = -k1 a' */
	Qa = -m.k1 * x[0] - b.Z * x[0] * x[2] + b.J * x[2] * x[2];
	/* eq. 7 (scaled, with torque): J11 b'' - B a'' - 1/2 Z a'^2 - J11 g sin b = -k2 b' - J11 m */
	Qb = -m.k2 * x[2] + 0.5 * b.Z * x[0] * x[0] + m.J11 * g * b.s - m.J11 * mt;
	GB_CHECK_ABS(b.K * dx[0] - b.B * dx[2], Qa, 1e-14, "alpha equation (eq. 6)");
	GB_CHECK_ABS(m.J11 * dx[2] - b.B * dx[0], Qb, 1e-14, "beta equation (eq. 7)");
	GB_CHECK_ABS(dx[1], x[2], 0, "x2' = x3");
}

int main(void)
{
	check_paper_values();
	check_invalid();
	check_linearisation();
	check_jacobian_fd();
	check_rhs_lagrange();
	return gb_test_done();
}
