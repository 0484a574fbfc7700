/*
 * test_stability.c: eigenvalues, the paper's Lyapunov functions and Floquet multipliers
 * at the equilibria (core/stability.h). References and tolerances:
 *
 *   - the Jacobian at both equilibria against MODEL.md's closed form, at gamma = 0 and
 *     in the forced case at four phases: 1e-14 absolute (entries O(1));
 *   - the eigenvalues against the roots of det(lambda I - A) = lambda^3 - tr A lambda^2
 *     + c1 lambda - det A by gsl_poly_complex_solve (an independent method): 1e-10
 *     absolute (simple roots, O(1));
 *   - Vdot = V A + A^T V against a central difference of V along the linearised flow
 *     y(t) = expm(A t) y0 (GSL's gsl_linalg_exponential_ss), h = 1e-4: error
 *     O(h^2 |V'''|) ~ 1e-8, tolerance 1e-7 absolute; V''' on y1 = y3 = 0 against the
 *     five-point difference of V(expm(A t) e2), h = 1e-3 (truncation ~1e-6, rounding
 *     ~1e-10): 1e-5 relative; against the paper's closed form -+2 (k1 J13^2 + k2 J33^2)
 *     (a J11)^2: 1e-12 relative; the paper's Vdot = -+diag(k1, 0, k2) exactly (residual
 *     <= 1e-10 of the scale, the code's own criterion, here checked to 1e-14);
 *   - Floquet: Liouville, det M = exp(integral of trace J) = exp(-a (J11 k1 + J33 k2) T)
 *     (closed form), the product of the three multipliers to 1e-9 relative; gamma = 0:
 *     M = expm(A T), so mu = exp(lambda T), each to 1e-9 relative; and the verdict
 *     against a direct simulation of the nonlinear model (dop853, rtol 1e-11) started at
 *     distance 1e-6 from the equilibrium: after N periods the distance is above 10x the
 *     start (unstable) or below 1/10 of it (stable), in four cases: the paper's
 *     parameters at gamma 0.2 (hanging stable, inverted unstable: as unforced), at
 *     gamma 2.7 (hanging destabilised by the vibration), and gamma 20, eta 10 (the
 *     inverted position stabilised by fast vibration: Kapitza's pendulum).
 *   - the marginal case k1 = 0 (alpha_dot = const is an equilibrium family): eigenvalue
 *     0, multiplier 1, the Lyapunov argument inconclusive;
 *   - a constant torque (test_torque, its own list of references below).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <gsl/gsl_linalg.h>
#include <gsl/gsl_poly.h>

#include "core/shooting.h"
#include "core/stability.h"
#include "tests/test.h"

/* MODEL.md's linearisation at equilibrium eq with gravity factor g. */
static void closed_form(const gb_model *m, int eq, double g, double A[9])
{
	double a = 1 / (m->J11 * m->J33 - m->J13 * m->J13);
	double B = eq == 1 ? -m->J13 : m->J13, c = eq == 1 ? -1 : 1;

	memset(A, 0, 9 * sizeof *A);
	A[0] = -a * m->J11 * m->k1;
	A[1] = a * B * m->J11 * c * g;
	A[2] = -a * B * m->k2;
	A[5] = 1;
	A[6] = -a * B * m->k1;
	A[7] = a * m->J33 * m->J11 * c * g;
	A[8] = -a * m->J33 * m->k2;
}

static void test_jacobian(const gb_model *m0)
{
	gb_model m = *m0;
	double A[9], C[9], x[3], T;
	int eq, i, q;

	m.gamma = 0.7;
	T = gb_model_period(&m);
	for (eq = 0; eq < 2; eq++) {
		gb_stability_eigen e;

		gb_stability_eigen_run(&m, 0, eq, &e, NULL);
		closed_form(&m, eq, 1, C);
		for (i = 0; i < 9; i++)
			GB_CHECK_ABS(e.A[i], C[i], 1e-14, "unforced A[%d] at eq %d", i, eq);
		gb_model_equilibrium(eq, x);
		for (q = 0; q < 4; q++) {
			double tau = 0.3 + q * T / 4;

			gb_model_jacobian(&m, tau, x, 0, A, NULL);
			closed_form(&m, eq, 1 + m.gamma * sin(m.eta * tau), C);
			for (i = 0; i < 9; i++)
				GB_CHECK_ABS(A[i], C[i], 1e-14, "forced J[%d] at eq %d, tau %g", i,
					     eq, tau);
		}
	}
}

/* Roots of det(lambda I - A) by gsl_poly_complex_solve, sorted like the eigenvalues. */
static int char_roots(const double A[9], double z[3][2])
{
	double tr = A[0] + A[4] + A[8];
	double c1 = A[0] * A[4] - A[1] * A[3] + A[0] * A[8] - A[2] * A[6] + A[4] * A[8] -
		    A[5] * A[7];
	double det = A[0] * (A[4] * A[8] - A[5] * A[7]) - A[1] * (A[3] * A[8] - A[5] * A[6]) +
		     A[2] * (A[3] * A[7] - A[4] * A[6]);
	double coef[4] = { -det, c1, -tr, 1 }, out[6];
	gsl_poly_complex_workspace *w = gsl_poly_complex_workspace_alloc(4);
	int rc, i, j;

	rc = gsl_poly_complex_solve(coef, 4, w, out);
	gsl_poly_complex_workspace_free(w);
	for (i = 0; i < 3; i++) {
		z[i][0] = out[2 * i];
		z[i][1] = out[2 * i + 1];
	}
	for (i = 1; i < 3; i++)       /* insertion sort: re descending, then im descending */
		for (j = i; j > 0 && (z[j][0] > z[j - 1][0] + 1e-12 ||
				      (fabs(z[j][0] - z[j - 1][0]) <= 1e-12 &&
				       z[j][1] > z[j - 1][1])); j--) {
			double t0 = z[j][0], t1 = z[j][1];

			z[j][0] = z[j - 1][0];
			z[j][1] = z[j - 1][1];
			z[j - 1][0] = t0;
			z[j - 1][1] = t1;
		}
	return rc;
}

static void test_eigenvalues(const gb_model *m0)
{
	static const double k1s[] = { 0.15, 0.5, 2.0 };
	gb_model m = *m0;
	size_t s;
	int eq, i;

	for (s = 0; s < sizeof k1s / sizeof k1s[0]; s++) {
		m.k1 = k1s[s];
		for (eq = 0; eq < 2; eq++) {
			gb_stability_eigen e;
			double z[3][2];

			GB_CHECK(gb_stability_eigen_run(&m, 0, eq, &e, NULL) == GB_OK, "eigen runs");
			GB_CHECK(char_roots(e.A, z) == GSL_SUCCESS, "polynomial roots");
			for (i = 0; i < 3; i++) {
				GB_CHECK_ABS(e.lambda[i][0], z[i][0], 1e-10, "re lambda %d, eq %d, "
					     "k1 %g", i, eq, m.k1);
				GB_CHECK_ABS(e.lambda[i][1], z[i][1], 1e-10, "im lambda %d, eq %d, "
					     "k1 %g", i, eq, m.k1);
			}
			/* MODEL.md: the hanging position is stable, the inverted unstable */
			GB_CHECK(e.verdict == (eq == 1 ? GB_VERDICT_STABLE : GB_VERDICT_UNSTABLE),
				 "unforced verdict at eq %d, k1 %g", eq, m.k1);
		}
	}
}

/* y^T S y */
static double qform(const double S[9], const double y[3])
{
	double s = 0;
	int i, j;

	for (i = 0; i < 3; i++)
		for (j = 0; j < 3; j++)
			s += y[i] * S[3 * i + j] * y[j];
	return s;
}

/* V(expm(A t) y0) */
static double V_along(const double V[9], const double A[9], double t, const double y0[3])
{
	double at[9], e[9], y[3];
	gsl_matrix_view Am = gsl_matrix_view_array(at, 3, 3), Em = gsl_matrix_view_array(e, 3, 3);
	int i;

	for (i = 0; i < 9; i++)
		at[i] = A[i] * t;
	gsl_linalg_exponential_ss(&Am.matrix, &Em.matrix, GSL_PREC_DOUBLE);
	for (i = 0; i < 3; i++)
		y[i] = e[3 * i] * y0[0] + e[3 * i + 1] * y0[1] + e[3 * i + 2] * y0[2];
	return qform(V, y);
}

static void test_lyapunov(const gb_model *m)
{
	static const double ys[3][3] = { { 0.3, -0.7, 0.2 }, { 1, 0, 0 }, { -0.1, 0.5, 0.9 } };
	static const double e2[3] = { 0, 1, 0 };
	int eq, i, s;

	for (eq = 0; eq < 2; eq++) {
		gb_lyapunov_check c;
		double h = 1e-4, h3 = 1e-3, f[5], d3;

		GB_CHECK(gb_stability_lyapunov(m, 0, eq, &c, NULL) == GB_OK, "lyapunov runs");
		for (s = 0; s < 3; s++) {
			double fd = (V_along(c.V, c.A, h, ys[s]) - V_along(c.V, c.A, -h, ys[s])) /
				    (2 * h);

			GB_CHECK_ABS(qform(c.Vdot, ys[s]), fd, 1e-7, "Vdot vs finite difference of "
				     "V along the flow, eq %d, y %d", eq, s);
		}
		for (i = 0; i < 5; i++)
			f[i] = V_along(c.V, c.A, (i - 2) * h3, e2);
		d3 = (f[4] - 2 * f[3] + 2 * f[1] - f[0]) / (2 * h3 * h3 * h3);
		GB_CHECK_REL(c.V3_y2, d3, 1e-5, "V''' on y1 = y3 = 0 vs finite differences, eq %d",
			     eq);
		GB_CHECK_REL(c.V3_y2, c.paper_V3_y2, 1e-12, "V''' vs the paper's closed form, "
			     "eq %d", eq);
		GB_CHECK(c.paper_residual <= 1e-14, "the paper's Vdot exactly, eq %d: %g", eq,
			 c.paper_residual);
		GB_CHECK(c.paper_holds, "paper's Vdot holds, eq %d", eq);
		GB_CHECK(c.null_dim == 1 && fabs(c.null_basis[0][1] - 1) <= 1e-14,
			 "Vdot = 0 on the y2 axis, eq %d", eq);
		GB_CHECK(c.order == 3, "first non-zero derivative on the set: third, eq %d", eq);
		GB_CHECK_ABS(c.range[2][0], 0, c.form_tol[2], "V'' = 0 on the set, eq %d", eq);
		/* Sylvester: minors of V at pi are J33/2, J33 J11/4, J11 (J11 J33 - J13^2)/8 */
		if (eq == 1) {
			GB_CHECK_REL(c.minors[2], m->J11 * (m->J11 * m->J33 - m->J13 * m->J13) / 8,
				     1e-14, "third minor of V at pi");
			GB_CHECK(c.positive_definite && c.Vdot_sign < 0, "V > 0, Vdot <= 0 at pi");
			GB_CHECK(c.verdict == GB_LYAP_ASYMPTOTICALLY_STABLE, "pi: asymptotically "
				 "stable by the argument");
		} else {
			GB_CHECK(!c.positive_definite && c.V_eig[2] > 0 && c.Vdot_sign > 0,
				 "V > 0 somewhere, Vdot >= 0 at 0");
			GB_CHECK(c.verdict == GB_LYAP_UNSTABLE, "0: unstable by the argument");
		}
	}
}

static int model_rhs(double t, const double *x, double *dx, void *p)
{
	gb_model_rhs(p, t, x, 0, dx);
	return 0;
}

/* Distance from the equilibrium after n periods, from distance d0 along (1, 1, 1). */
static double simulate_distance(gb_model *m, int eq, double d0, int n)
{
	gb_ode_system sys = { model_rhs, 3, m, NULL, NULL };
	gb_ode_opts o = { .rtol = 1e-11, .atol = 1e-16 };
	gb_ode *ode = gb_ode_new(&gb_stepper_dop853, &sys, &o, NULL);
	double x0[3], x[3], t1 = n * gb_model_period(m), d;
	int i;

	gb_model_equilibrium(eq, x0);
	for (i = 0; i < 3; i++)
		x[i] = x0[i] + d0 / sqrt(3.0);
	gb_ode_reset(ode, 0, x);
	while (gb_ode_t(ode) < t1)
		if (gb_ode_step(ode, t1) != GB_OK)
			break;
	d = 0;
	for (i = 0; i < 3; i++)
		d = hypot(d, gb_ode_x(ode)[i] - x0[i]);
	gb_ode_free(ode);
	return d;
}

/* Liouville's closed form: log det M = -a (J11 k1 + J33 k2) T. */
static double log_det_exact(const gb_model *m)
{
	return -(m->J11 * m->k1 + m->J33 * m->k2) / (m->J11 * m->J33 - m->J13 * m->J13) *
	       gb_model_period(m);
}

typedef struct floquet_case {
	double gamma, eta;      /* forcing */
	int periods;            /* of the direct simulation */
	gb_verdict want[2];     /* forced verdict: inverted, hanging */
} floquet_case;

static void test_floquet(const gb_model *m0)
{
	static const floquet_case cases[] = {
		{ 0.2, 0.12, 20, { GB_VERDICT_UNSTABLE, GB_VERDICT_STABLE } },
		{ 2.7, 0.12, 20, { GB_VERDICT_UNSTABLE, GB_VERDICT_UNSTABLE } },
		{ 20, 10, 200, { GB_VERDICT_STABLE, GB_VERDICT_STABLE } },
	};
	gb_floquet_opts o = { &gb_stepper_dop853, 1e-12 };
	size_t c;
	int eq, i;

	for (c = 0; c < sizeof cases / sizeof cases[0]; c++) {
		gb_model m = *m0;

		m.gamma = cases[c].gamma;
		m.eta = cases[c].eta;
		for (eq = 0; eq < 2; eq++) {
			gb_floquet f;
			double lp = 0, d0 = 1e-6, d;

			GB_CHECK(gb_stability_floquet(&m, 0, eq, &o, NULL, NULL, &f, NULL) == GB_OK,
				 "floquet runs");
			for (i = 0; i < 3; i++)
				lp += log(hypot(f.mu[i][0], f.mu[i][1]));
			/* the product of the multipliers is real and positive: compare logs */
			GB_CHECK_REL(exp(lp - log_det_exact(&m)), 1.0, 1e-9, "Liouville: prod mu "
				     "vs exp(int trace J), gamma %g, eq %d", m.gamma, eq);
			GB_CHECK_REL(f.trace_integral, log_det_exact(&m), 1e-12, "Simpson's "
				     "integral of the constant trace");
			GB_CHECK(f.liouville_residual <= 1e-9, "integrated det vs Liouville: %g",
				 f.liouville_residual);
			GB_CHECK(f.verdict == cases[c].want[eq], "forced verdict gamma %g eta %g "
				 "eq %d: %s (|mu| %g)", m.gamma, m.eta, eq,
				 gb_verdict_name(f.verdict), f.modulus_max);
			d = simulate_distance(&m, eq, d0, cases[c].periods);
			printf("gamma %g eta %g eq %d: |mu|max %.6g, distance after %d T: %.3g\n",
			       m.gamma, m.eta, eq, f.modulus_max, cases[c].periods, d);
			GB_CHECK(f.verdict == GB_VERDICT_UNSTABLE ? d > 10 * d0 : d < 0.1 * d0,
				 "direct simulation agrees with the forced verdict %s: distance %g "
				 "after %d T", gb_verdict_name(f.verdict), d, cases[c].periods);
		}
	}
}

/* gamma = 0: M = expm(A T), so the multipliers are exp(lambda T). */
static void test_unforced_limit(const gb_model *m0)
{
	gb_model m = *m0;
	gb_floquet_opts o = { &gb_stepper_dop853, 1e-12 };
	int eq, i, j;

	m.gamma = 0;
	for (eq = 0; eq < 2; eq++) {
		gb_stability_eigen e;
		gb_floquet f;
		double T = gb_model_period(&m), z[3][2];

		gb_stability_eigen_run(&m, 0, eq, &e, NULL);
		GB_CHECK(gb_stability_floquet(&m, 0, eq, &o, NULL, NULL, &f, NULL) == GB_OK,
			 "floquet at gamma 0");
		for (i = 0; i < 3; i++) {
			double r = exp(e.lambda[i][0] * T);

			z[i][0] = r * cos(e.lambda[i][1] * T);
			z[i][1] = r * sin(e.lambda[i][1] * T);
		}
		/* match each multiplier to the nearest exp(lambda T) */
		for (i = 0; i < 3; i++) {
			double best = HUGE_VAL, mod = hypot(f.mu[i][0], f.mu[i][1]);

			for (j = 0; j < 3; j++)
				best = fmin(best, hypot(f.mu[i][0] - z[j][0], f.mu[i][1] - z[j][1]));
			GB_CHECK(best <= 1e-9 * mod, "gamma 0, eq %d: mu %d = (%g, %g) is exp(lambda "
				 "T) to %.3g relative (1e-9)", eq, i, f.mu[i][0], f.mu[i][1],
				 best / mod);
		}
		GB_CHECK(f.verdict == e.verdict, "gamma 0: forced verdict = unforced, eq %d", eq);
	}
}

static void test_marginal(const gb_model *m0)
{
	gb_model m = *m0;
	gb_floquet_opts o = { &gb_stepper_dop853, 1e-12 };
	gb_stability_eigen e;
	gb_lyapunov_check c;
	gb_floquet f;

	m.k1 = 0;
	m.gamma = 0.2;
	gb_stability_eigen_run(&m, 0, 1, &e, NULL);
	GB_CHECK(e.verdict == GB_VERDICT_MARGINAL, "k1 = 0: eigenvalue 0, marginal (%g)",
		 e.max_re);
	gb_stability_lyapunov(&m, 0, 1, &c, NULL);
	GB_CHECK(c.null_dim == 2 && c.verdict == GB_LYAP_INCONCLUSIVE,
		 "k1 = 0: Vdot = -k2 y3^2 vanishes on a plane; the argument is inconclusive");
	GB_CHECK(gb_stability_floquet(&m, 0, 1, &o, NULL, NULL, &f, NULL) == GB_OK, "floquet k1 0");
	GB_CHECK_ABS(f.modulus_max, 1, 1e-10, "k1 = 0: multiplier 1 (alpha_dot = const)");
	GB_CHECK(f.verdict == GB_VERDICT_MARGINAL, "k1 = 0: forced verdict marginal");
}

static int cancel_now(double f, void *ctx)
{
	(void)f;
	(void)ctx;
	return 1;
}

static void test_errors(const gb_model *m0)
{
	gb_model m = *m0;
	gb_floquet_opts o = { &gb_stepper_dop853, 1e-12 }, rk4 = { &gb_stepper_rk4, 1e-12 };
	gb_error err = { 0 };
	gb_floquet f;

	GB_CHECK(gb_stability_floquet(&m, 0, 0, &o, cancel_now, NULL, &f, &err) == GB_ECANCELED,
		 "cancel");
	GB_CHECK(gb_stability_floquet(&m, 0, 0, &rk4, NULL, NULL, &f, &err) == GB_EINVAL,
		 "a fixed-step method is refused");
	m.eta = 0.001;
	GB_CHECK(gb_stability_growth(&m, 0) > GB_STABILITY_GROWTH_MAX, "slow forcing: growth");
	GB_CHECK(gb_stability_floquet(&m, 0, 0, &o, NULL, NULL, &f, &err) == GB_EINVAL &&
		 strcmp(err.field, "model") == 0, "too slow a forcing is refused");
}

/*
 * A constant torque mt with gamma = 0 (core/stability.h): the equilibria move to
 * beta = asin mt and pi - asin mt. References: the right-hand side with the torque
 * vanishes there (1e-15); the Jacobian against a central difference of gb_model_rhs with
 * the torque (h = 1e-6: truncation ~1e-12, rounding ~1e-10; 1e-8 absolute); the
 * eigenvalues against the characteristic polynomial's roots (1e-10); the Floquet
 * multipliers against exp(lambda T) (gamma = 0, J constant: M = expm(A T); 1e-9
 * relative); V against half the Hessian of E_m = E + J11 mt beta by central second
 * differences (h = 1e-4: 1e-6 absolute), Vdot = s diag(k1, 0, k2) (the energy's rate),
 * V''' on y1 = y3 = 0 against the closed form (1e-10 relative); the verdicts against a
 * direct integration with the torque started 1e-6 away (grows / decays over 20 T).
 * Refused: mt != 0 with gamma != 0 (no equilibrium), |mt| > 1.
 */
static double energy_m(const gb_model *m, double mt, const double x[3])
{
	return gb_model_energy(m, x) + m->J11 * mt * x[1];
}

static void test_torque(const gb_model *m0)
{
	static const double mts[] = { 0.3, -0.6 };
	gb_model m = *m0;
	gb_ode_opts o = { .rtol = 1e-11, .atol = 1e-16 };
	gb_floquet_opts fo = { &gb_stepper_dop853, 1e-12 };
	gb_error err;
	size_t s;
	int eq, i, j;

	m.gamma = 0;
	for (s = 0; s < sizeof mts / sizeof mts[0]; s++) {
		double mt = mts[s];
		gb_torque tq;

		memset(&tq, 0, sizeof tq);
		tq.kind = GB_TORQUE_CONSTANT;
		tq.amplitude = mt;
		for (eq = 0; eq < 2; eq++) {
			gb_stability_eigen e;
			gb_lyapunov_check c;
			gb_floquet f;
			double x[3], dx[3], z[3][2], H[9], out[6], x0[3], d;
			const double h = 1e-6, hh = 1e-4, sg = eq == 1 ? -1 : 1;

			gb_stability_equilibrium(mt, eq, x);
			GB_CHECK_ABS(sin(x[1]), mt, 1e-15, "sin beta* = mt (eq %d)", eq);
			gb_model_rhs(&m, 0.7, x, mt, dx);
			for (i = 0; i < 3; i++)
				GB_CHECK_ABS(dx[i], 0, 1e-15, "f(x*) = 0 with the torque, eq %d", eq);
			GB_CHECK(gb_stability_eigen_run(&m, mt, eq, &e, NULL) == GB_OK, "eigen");
			for (j = 0; j < 3; j++) {
				double xp[3], xm[3], fp[3], fm[3];

				memcpy(xp, x, sizeof xp);
				memcpy(xm, x, sizeof xm);
				xp[j] += h;
				xm[j] -= h;
				gb_model_rhs(&m, 0, xp, mt, fp);
				gb_model_rhs(&m, 0, xm, mt, fm);
				for (i = 0; i < 3; i++)
					GB_CHECK_ABS(e.A[3 * i + j], (fp[i] - fm[i]) / (2 * h), 1e-8,
						     "torque %g: A[%d][%d] by differences, eq %d", mt,
						     i, j, eq);
			}
			GB_CHECK(char_roots(e.A, z) == GSL_SUCCESS, "polynomial roots");
			for (i = 0; i < 3; i++) {
				GB_CHECK_ABS(e.lambda[i][0], z[i][0], 1e-10, "torque: re lambda %d", i);
				GB_CHECK_ABS(e.lambda[i][1], z[i][1], 1e-10, "torque: im lambda %d", i);
			}
			GB_CHECK(e.verdict == (eq == 1 ? GB_VERDICT_STABLE : GB_VERDICT_UNSTABLE),
				 "torque %g: eq %d verdict %s", mt, eq, gb_verdict_name(e.verdict));
			GB_CHECK(gb_stability_floquet(&m, mt, eq, &fo, NULL, NULL, &f, NULL) == GB_OK,
				 "floquet with a torque");
			for (i = 0; i < 3; i++) {
				double r = exp(e.lambda[i][0] * f.T), ph = e.lambda[i][1] * f.T;
				double want[2] = { r * cos(ph), r * sin(ph) }, best = INFINITY;
				int k;

				for (k = 0; k < 3; k++)
					best = fmin(best, hypot(f.mu[k][0] - want[0],
								f.mu[k][1] - want[1]));
				GB_CHECK(best <= 1e-9 * r, "torque %g, eq %d: mu = exp(lambda T) "
					 "(%.3g of %.3g)", mt, eq, best, r);
			}
			GB_CHECK(gb_stability_lyapunov(&m, mt, eq, &c, NULL) == GB_OK, "lyapunov");
			for (i = 0; i < 3; i++)
				for (j = 0; j < 3; j++) {
					double a[3], v[4];
					int k, pi, pj;

					for (k = 0; k < 4; k++) {
						pi = k < 2 ? 1 : -1;
						pj = k % 2 ? -1 : 1;
						memcpy(a, x, sizeof a);
						a[i] += pi * hh;
						a[j] += pj * hh;
						v[k] = energy_m(&m, mt, a);
					}
					H[3 * i + j] = (v[0] - v[1] - v[2] + v[3]) / (4 * hh * hh);
					GB_CHECK_ABS(c.V[3 * i + j], -0.5 * sg * H[3 * i + j], 1e-6,
						     "torque %g: V[%d][%d] = +-E_m's Hessian / 2, eq %d",
						     mt, i, j, eq);
				}
			GB_CHECK(c.paper_holds, "torque: Vdot = -+diag(k1, 0, k2) (residual %.3g)",
				 c.paper_residual);
			GB_CHECK_REL(c.V3_y2, c.paper_V3_y2, 1e-10, "torque %g: V''' closed form, "
				     "eq %d", mt, eq);
			GB_CHECK(c.verdict == (eq == 1 ? GB_LYAP_ASYMPTOTICALLY_STABLE
					       : GB_LYAP_UNSTABLE), "torque: Lyapunov verdict eq %d",
				 eq);
			for (i = 0; i < 3; i++)
				x0[i] = x[i] + 1e-6 / sqrt(3.0);
			GB_CHECK(gb_shooting_orbit_torque(&m, &tq, &gb_stepper_dop853, &o, x0, 20,
							  2, out, NULL, NULL, NULL) == GB_OK,
				 "direct integration");
			d = 0;
			for (i = 0; i < 3; i++)
				d = hypot(d, out[3 + i] - x[i]);
			GB_CHECK(eq == 1 ? d < 1e-7 : d > 1e-5, "torque %g, eq %d: the direct "
				 "integration %s (%.3g from 1e-6)", mt, eq, eq == 1 ? "decays"
				 : "grows", d);
		}
	}
	memset(&err, 0, sizeof err);
	GB_CHECK(gb_stability_torque_check(&m, 1.2, &err) == GB_EINVAL &&
		 strcmp(err.field, "torque/value") == 0, "|mt| > 1 refused");
	m.gamma = 0.5;
	memset(&err, 0, sizeof err);
	{
		gb_stability_eigen e;

		GB_CHECK(gb_stability_eigen_run(&m, 0.1, 0, &e, &err) == GB_EINVAL &&
			 strcmp(err.field, "torque") == 0, "gamma != 0 with a torque refused");
		printf("refused: %s\n", err.msg);
	}
}

int main(void)
{
	gb_model m;

	gb_model_init_paper(&m);
	test_jacobian(&m);
	test_eigenvalues(&m);
	test_lyapunov(&m);
	test_floquet(&m);
	test_unforced_limit(&m);
	test_marginal(&m);
	test_errors(&m);
	test_torque(&m);
	return gb_test_done();
}
