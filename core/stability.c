/*
 * stability.c: eigenvalues, the paper's Lyapunov functions and Floquet multipliers at
 * the equilibria (stability.h).
 *
 * The linearisation. At an equilibrium x1 = x3 = 0 and sin x2 = 0, so u = v = 0 and,
 * to first order, u = -k1 y1 and v = J11 g c y2 - k2 y3 with c = cos x2 (-1 hanging,
 * +1 inverted) and g = 1 + gamma sin(eta tau); K = J33 at both, B = -J13 at pi and +J13
 * at 0, A = J11 J33 - J13^2 = 1 / a. Hence
 *
 *   y1' = a (-J11 k1 y1 + B J11 c g y2 - B k2 y3)
 *   y2' = y3
 *   y3' = a (-B k1 y1 + J33 J11 c g y2 - J33 k2 y3)
 *
 * which is MODEL.md's form at (0, pi, 0) and the paper's section 3 at (0, 0, 0). We take
 * the matrix from gb_model_jacobian rather than from these lines, so that the check in
 * the tests (against the closed forms) covers the code that the integrators use.
 * trace J = -a (J11 k1 + J33 k2) does not depend on tau: the forcing only enters the
 * column of y2, so Liouville gives det M = exp(-a (J11 k1 + J33 k2) T).
 *
 * The paper's Lyapunov functions, derived. The energy E = 1/2 K x1^2 + 1/2 J11 x3^2
 * - B x1 x3 + J11 (1 + cos x2) has dE/dtau = -k1 x1^2 - k2 x3^2 along the unforced flow
 * (the power of the two damping torques). At beta = pi + y2: K = J33, B = -J13 and
 * J11 (1 + cos(pi + y2)) = J11 y2^2 / 2 + O(y2^4), so the quadratic part of E is
 *
 *   V = 1/2 J33 y1^2 + 1/2 J11 y2^2 + 1/2 J11 y3^2 + J13 y1 y3        (the paper's V)
 *
 * and at beta = 0 + x2: B = J13, J11 (1 + cos x2) = 2 J11 - J11 x2^2 / 2 + ..., so
 *
 *   V = -(E - 2 J11)_2 = -1/2 J33 x1^2 + 1/2 J11 x2^2 - 1/2 J11 x3^2 + J13 x1 x3.
 *
 * Since grad E vanishes at the equilibrium, the derivative of the quadratic part along
 * the linear flow is the quadratic part of dE/dtau: Vdot = -k1 y1^2 - k2 y3^2 at pi and
 * Vdot = +k1 x1^2 + k2 x3^2 at 0, exactly as the paper claims (its positive-definiteness
 * condition reads J11 J33 - J13^2 > 0, the determinant of the (y1, y3) block: the paper
 * prints J33^2). On {y1 = y3 = 0} (y = (0, y2, 0)): Vdot = 0, Vddot = 0, and the first
 * non-zero derivative is the third, V''' = -+2 (k1 J13^2 + k2 J33^2) (a J11)^2 y2^2: the
 * paper prints it with two dots in its first block and three in the second. The code
 * does not assume any of this: it forms S_{k+1} = S_k A + A^T S_k from the Jacobian and
 * tests the forms, so a wrong claim would show as paper_holds = 0.
 *
 * Floquet. Phi' = J(tau) Phi over [0, T] in pieces of growth at most e^2 (from the bound
 * rho = max ||J||_inf), each started from the identity with atol = rtol: every piece is
 * well conditioned, its determinant accurate, and the products are kept normalised with
 * a log scale. The small multipliers come from the second compound and the determinant
 * (stability.h), which the eigenvalues of M alone lose when |mu1 / mu3| ~ 1e40.
 */
#include "core/stability.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_eigen.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_matrix.h>

/* Largest growth of one Floquet piece, e^GB_STAB_PIECE_GROWTH (see the file comment). */
#define GB_STAB_PIECE_GROWTH 2.0
/* Panels of the Simpson rule for the integral of trace J. */
#define GB_STAB_SIMPSON_PANELS 64

const char *gb_verdict_name(gb_verdict v)
{
	return v == GB_VERDICT_STABLE ? "stable" : v == GB_VERDICT_UNSTABLE ? "unstable"
	       : "marginal";
}

const char *gb_lyapunov_verdict_name(gb_lyapunov_verdict v)
{
	return v == GB_LYAP_ASYMPTOTICALLY_STABLE ? "asymptotically stable"
	       : v == GB_LYAP_UNSTABLE ? "unstable" : "inconclusive";
}

/* ---- small dense helpers (3x3, row-major) --------------------------------------- */

static void gb_stab_mul(const double a[9], const double b[9], double c[9])
{
	double t[9];
	int i, j, k;

	for (i = 0; i < 3; i++)
		for (j = 0; j < 3; j++) {
			double s = 0;

			for (k = 0; k < 3; k++)
				s += a[3 * i + k] * b[3 * k + j];
			t[3 * i + j] = s;
		}
	memcpy(c, t, sizeof t);
}

static double gb_stab_maxabs(const double *a, size_t n)
{
	double s = 0;
	size_t i;

	for (i = 0; i < n; i++)
		s = fmax(s, fabs(a[i]));
	return s;
}

static double gb_stab_det(const double a[9])
{
	return a[0] * (a[4] * a[8] - a[5] * a[7]) - a[1] * (a[3] * a[8] - a[5] * a[6]) +
	       a[2] * (a[3] * a[7] - a[4] * a[6]);
}

/* Largest row sum of |a|: the induced infinity norm, a bound on the growth rate. */
static double gb_stab_norm_inf(const double a[9])
{
	double s = 0;
	int i;

	for (i = 0; i < 3; i++)
		s = fmax(s, fabs(a[3 * i]) + fabs(a[3 * i + 1]) + fabs(a[3 * i + 2]));
	return s;
}

/*
 * The second compound C2(a): the 2x2 minors, rows and columns indexed by the pairs
 * (0,1), (0,2), (1,2). Its eigenvalues are the products of pairs of a's, and
 * C2(a b) = C2(a) C2(b) (Cauchy-Binet).
 */
static void gb_stab_compound2(const double a[9], double c[9])
{
	static const int pr[3][2] = { { 0, 1 }, { 0, 2 }, { 1, 2 } };
	int p, q;

	for (p = 0; p < 3; p++)
		for (q = 0; q < 3; q++) {
			int i = pr[p][0], j = pr[p][1], k = pr[q][0], l = pr[q][1];

			c[3 * p + q] = a[3 * i + k] * a[3 * j + l] - a[3 * i + l] * a[3 * j + k];
		}
}

/* ---- eigenvalues ---------------------------------------------------------------- */

/* Real part descending, then imaginary part descending. */
static int gb_stab_cmp_re(const void *pa, const void *pb)
{
	const double *x = pa, *y = pb;

	if (x[0] != y[0])
		return x[0] > y[0] ? -1 : 1;
	if (x[1] != y[1])
		return x[1] > y[1] ? -1 : 1;
	return 0;
}

gb_status gb_stability_eigenvalues(const double a[9], double lambda[3][2])
{
	gsl_eigen_nonsymm_workspace *w = NULL;
	gsl_vector_complex *ev = NULL;
	double tmp[9];
	gsl_matrix_view A = gsl_matrix_view_array(tmp, 3, 3);
	gb_status rc = GB_ENOMEM;
	int i;

	/* GSL's default handler aborts; core never aborts (as in gb_ode_new). */
	gsl_set_error_handler_off();
	memcpy(tmp, a, sizeof tmp);
	w = gsl_eigen_nonsymm_alloc(3);
	ev = gsl_vector_complex_alloc(3);
	if (w == NULL || ev == NULL)
		goto cleanup;
	gsl_eigen_nonsymm_params(0, 1, w);   /* balance: entries of M span decades */
	rc = GB_ENOCONV;
	if (gsl_eigen_nonsymm(&A.matrix, ev, w) != GSL_SUCCESS)
		goto cleanup;
	for (i = 0; i < 3; i++) {
		gsl_complex z = gsl_vector_complex_get(ev, (size_t)i);

		lambda[i][0] = GSL_REAL(z) + 0.0;   /* + 0.0: no "-0" in results */
		lambda[i][1] = GSL_IMAG(z) + 0.0;
	}
	qsort(lambda, 3, sizeof lambda[0], gb_stab_cmp_re);
	rc = GB_OK;
cleanup:
	gsl_vector_complex_free(ev);
	gsl_eigen_nonsymm_free(w);
	return rc;
}

/* Eigenvalues (ascending) and orthonormal eigenvectors (rows of vec) of symmetric s. */
static gb_status gb_stab_eig_sym(const double s[9], double val[3], double vec[3][3])
{
	gsl_eigen_symmv_workspace *w = NULL;
	gsl_vector *ev = NULL;
	gsl_matrix *evec = NULL;
	double tmp[9];
	gsl_matrix_view S = gsl_matrix_view_array(tmp, 3, 3);
	gb_status rc = GB_ENOMEM;
	int i, j;

	gsl_set_error_handler_off();
	memcpy(tmp, s, sizeof tmp);
	w = gsl_eigen_symmv_alloc(3);
	ev = gsl_vector_alloc(3);
	evec = gsl_matrix_alloc(3, 3);
	if (w == NULL || ev == NULL || evec == NULL)
		goto cleanup;
	rc = GB_ENOCONV;
	if (gsl_eigen_symmv(&S.matrix, ev, evec, w) != GSL_SUCCESS)
		goto cleanup;
	gsl_eigen_symmv_sort(ev, evec, GSL_EIGEN_SORT_VAL_ASC);
	for (i = 0; i < 3; i++) {
		val[i] = gsl_vector_get(ev, (size_t)i);
		for (j = 0; j < 3; j++)
			vec[i][j] = gsl_matrix_get(evec, (size_t)j, (size_t)i);
	}
	rc = GB_OK;
cleanup:
	gsl_matrix_free(evec);
	gsl_vector_free(ev);
	gsl_eigen_symmv_free(w);
	return rc;
}

gb_status gb_stability_torque_check(const gb_model *m, double mt, gb_error *err)
{
	if (!isfinite(mt))
		return gb_error_set(err, GB_EINVAL, "torque/value", "the torque must be finite");
	if (mt == 0)
		return GB_OK;
	if (m->gamma != 0)
		return gb_error_set(err, GB_EINVAL, "torque", "with the support vibrating "
				    "(gamma = %.10g) a torque m = %.10g leaves no equilibrium: "
				    "x1 = x3 = 0 needs (1 + gamma sin(eta tau)) sin beta = m at "
				    "every tau, which no constant beta meets unless m = 0; its "
				    "periodic orbits are the ihb kind's (or shooting's)", m->gamma,
				    mt);
	if (!(fabs(mt) <= 1))
		return gb_error_set(err, GB_EINVAL, "torque/value", "a torque |m| = %.17g > 1 "
				    "exceeds the largest gravity moment (sin beta = m has no "
				    "root): no equilibrium, the body is driven round", fabs(mt));
	return GB_OK;
}

void gb_stability_equilibrium(double mt, int eq, double x[3])
{
	double b = asin(mt);

	x[0] = x[2] = 0;
	x[1] = eq == 1 ? M_PI - b : b;
}

/* The unforced Jacobian at equilibrium eq with torque mt. */
static void gb_stab_jacobian0(const gb_model *m, double mt, int eq, double A[9])
{
	gb_model m0 = *m;
	double x[3];

	m0.gamma = 0;
	gb_stability_equilibrium(mt, eq, x);
	gb_model_jacobian(&m0, 0, x, mt, A, NULL);
}

gb_status gb_stability_eigen_run(const gb_model *m, double mt, int eq,
				 gb_stability_eigen *out, gb_error *err)
{
	gb_status rc;
	int i, any_out = 0, all_in = 1;

	memset(out, 0, sizeof *out);
	rc = gb_stability_torque_check(m, mt, err);
	if (rc != GB_OK)
		return rc;
	gb_stab_jacobian0(m, mt, eq, out->A);
	rc = gb_stability_eigenvalues(out->A, out->lambda);
	if (rc != GB_OK)
		return gb_error_set(err, rc, "", "the eigenvalues of the linearisation at "
				    "equilibrium %d failed (%s)", eq, gb_status_str(rc));
	for (i = 0; i < 3; i++) {
		double re = out->lambda[i][0];
		double tol = GB_STABILITY_EIG_TOL * (1 + hypot(re, out->lambda[i][1]));

		if (re > tol)
			any_out = 1;
		if (!(re < -tol))
			all_in = 0;
	}
	out->max_re = out->lambda[0][0];
	out->margin = GB_STABILITY_EIG_TOL * (1 + hypot(out->lambda[0][0], out->lambda[0][1]));
	out->verdict = any_out ? GB_VERDICT_UNSTABLE : all_in ? GB_VERDICT_STABLE
		       : GB_VERDICT_MARGINAL;
	return GB_OK;
}

/* ---- the paper's Lyapunov functions --------------------------------------------- */

/*
 * K, B, cos beta* and A at the equilibrium: without a torque the exact values at beta = 0
 * and pi (K = J33, B = +-J13, cos = +-1; sin pi is not 0 in doubles), so the forms are the
 * paper's to the bit; with one, gb_model_beta_fns at beta*.
 */
static void gb_stab_beta_fns(const gb_model *m, double mt, int eq, gb_beta_fns *f)
{
	double x[3];

	if (mt != 0) {
		gb_stability_equilibrium(mt, eq, x);
		gb_model_beta_fns(m, x[1], f);
		return;
	}
	memset(f, 0, sizeof *f);
	f->K = m->J33;
	f->B = eq == 1 ? -m->J13 : m->J13;
	f->c = eq == 1 ? -1 : 1;
	f->A = m->J11 * m->J33 - m->J13 * m->J13;
}

void gb_stability_paper_V(const gb_model *m, double mt, int eq, double V[9])
{
	/* Hanging: +E (a minimum of the potential); inverted: -E, in which the potential's
	 * maximum becomes the positive x2^2 term (derivation in the file comment). With a
	 * torque, E_m's quadratic part at beta* (K, B at beta*, U'' = -J11 cos beta*):
	 * at mt = 0 these are exactly the paper's entries (K = J33, B = -+J13, cos = -+1). */
	double s = eq == 1 ? 1.0 : -1.0;
	gb_beta_fns f;

	gb_stab_beta_fns(m, mt, eq, &f);
	memset(V, 0, 9 * sizeof *V);
	V[0] = 0.5 * s * f.K;
	V[4] = -0.5 * s * m->J11 * f.c;
	V[8] = 0.5 * s * m->J11;
	V[2] = V[6] = -0.5 * s * f.B;
}

/* S A + A^T S, symmetrised against rounding. */
static void gb_stab_lie(const double S[9], const double A[9], double out[9])
{
	double SA[9];
	int i, j;

	gb_stab_mul(S, A, SA);
	for (i = 0; i < 3; i++)
		for (j = 0; j < 3; j++)
			out[3 * i + j] = SA[3 * i + j] + SA[3 * j + i];
	for (i = 0; i < 3; i++)
		for (j = i + 1; j < 3; j++)
			out[3 * j + i] = out[3 * i + j] = 0.5 * (out[3 * i + j] + out[3 * j + i]);
}

/* [min, max] eigenvalue of S restricted to the span of the nd rows of basis. */
static gb_status gb_stab_restricted_range(const double S[9], double basis[3][3],
					  size_t nd, double range[2])
{
	double R[9] = { 0 }, val[3], vec[3][3];
	size_t p, q;
	int i, j;
	gb_status rc;

	for (p = 0; p < nd; p++)
		for (q = 0; q < nd; q++) {
			double s = 0;

			for (i = 0; i < 3; i++)
				for (j = 0; j < 3; j++)
					s += basis[p][i] * S[3 * i + j] * basis[q][j];
			R[3 * p + q] = s;
		}
	if (nd == 1) {
		range[0] = range[1] = R[0];
		return GB_OK;
	}
	/* Pad to 3x3 with R[0] on the diagonal: a diagonal entry of the 2x2 block lies
	 * between its eigenvalues (Cauchy interlacing), so the range is unchanged. */
	for (p = nd; p < 3; p++)
		R[3 * p + p] = R[0];
	rc = gb_stab_eig_sym(R, val, vec);
	if (rc != GB_OK)
		return rc;
	range[0] = val[0];
	range[1] = val[2];
	return GB_OK;
}

/*
 * The verdict of the argument: the first non-zero derivative of V on {Vdot = 0} (order
 * 1: Vdot itself, when it is definite) must be of odd order and definite, with sign
 * sigma. Then V definite of sign -sigma gives asymptotic stability (Lyapunov, and
 * Mukherjee and Chen's higher-derivative form); V taking values of sign sigma
 * arbitrarily near 0 gives instability (Chetaev's; for the linear flow: a bounded orbit
 * would have its omega-limit set inside {Vdot = 0}, whose only invariant subset is 0,
 * while |V| only grows along it).
 */
static gb_lyapunov_verdict gb_stab_lyap_verdict(const gb_lyapunov_check *c, double tol0)
{
	double lo, hi;
	int sigma;

	if (c->Vdot_sign == 0 || c->order == 0 || c->order % 2 == 0)
		return GB_LYAP_INCONCLUSIVE;
	lo = c->range[c->order][0];
	hi = c->range[c->order][1];
	if (c->order == 1) {
		lo = c->Vdot_eig[0];
		hi = c->Vdot_eig[2];
	}
	if (hi < -c->form_tol[c->order])
		sigma = -1;
	else if (lo > c->form_tol[c->order])
		sigma = 1;
	else
		return GB_LYAP_INCONCLUSIVE;
	if (sigma < 0 ? c->positive_definite : c->V_eig[2] < -tol0)
		return GB_LYAP_ASYMPTOTICALLY_STABLE;
	if (sigma > 0 ? c->V_eig[2] > tol0 : c->V_eig[0] < -tol0)
		return GB_LYAP_UNSTABLE;
	return GB_LYAP_INCONCLUSIVE;
}

/* Vdot's sign structure and the orthonormal basis of its null space. */
static gb_status gb_stab_lyap_null(gb_lyapunov_check *c)
{
	double vec[3][3];
	gb_status rc = gb_stab_eig_sym(c->Vdot, c->Vdot_eig, vec);
	double t = c->form_tol[1];
	int i;

	if (rc != GB_OK)
		return rc;
	if (c->Vdot_eig[2] <= t)
		c->Vdot_sign = -1;
	else if (c->Vdot_eig[0] >= -t)
		c->Vdot_sign = 1;
	else
		c->Vdot_sign = 0;
	c->null_dim = 0;
	if (c->Vdot_sign == 0)
		return GB_OK;
	for (i = 0; i < 3; i++) {
		double *b = c->null_basis[c->null_dim];
		int j, jm = 0;

		if (!(fabs(c->Vdot_eig[i]) <= t))
			continue;
		memcpy(b, vec[i], sizeof vec[i]);
		for (j = 1; j < 3; j++)
			if (fabs(b[j]) > fabs(b[jm]))
				jm = j;
		/* an eigenvector's sign is arbitrary: fix it, for a deterministic result */
		for (j = 0; b[jm] < 0 && j < 3; j++)
			b[j] = -b[j] + 0.0;
		c->null_dim++;
	}
	return GB_OK;
}

/*
 * The third derivative on y1 = y3 = 0, coefficient of y2^2 (sign s: + at the inverted
 * one). Vdot = s (k1 y1^2 + k2 y3^2), so V^(3) = 2 s (k1 y1'^2 + k2 y3'^2) on that line
 * (the terms with y1, y3 vanish), with y1' = B J11 c y2 / A and y3' = K J11 c y2 / A
 * (c = cos beta*): 2 s (k1 B^2 + k2 K^2) (J11 c / A)^2, the paper's
 * 2 s (k1 J13^2 + k2 J33^2) (a J11)^2 at mt = 0.
 */
static double gb_stab_paper_V3(const gb_model *m, double mt, int eq, double s)
{
	double aJ;
	gb_beta_fns f;

	gb_stab_beta_fns(m, mt, eq, &f);
	aJ = m->J11 * f.c / f.A;
	return 2 * s * (m->k1 * f.B * f.B + m->k2 * f.K * f.K) * aJ * aJ;
}

gb_status gb_stability_lyapunov(const gb_model *m, double mt, int eq,
				gb_lyapunov_check *out, gb_error *err)
{
	double S[GB_STABILITY_KMAX + 1][9], nV, nA, val[3], vec[3][3], s = eq == 1 ? -1 : 1;
	gb_status rc;
	int k;

	memset(out, 0, sizeof *out);
	rc = gb_stability_torque_check(m, mt, err);
	if (rc != GB_OK)
		return rc;
	gb_stab_jacobian0(m, mt, eq, out->A);
	gb_stability_paper_V(m, mt, eq, out->V);
	nV = gb_stab_maxabs(out->V, 9);
	nA = gb_stab_maxabs(out->A, 9);
	memcpy(S[0], out->V, sizeof S[0]);
	for (k = 1; k <= GB_STABILITY_KMAX; k++) {
		gb_stab_lie(S[k - 1], out->A, S[k]);
		out->form_tol[k] = GB_STABILITY_FORM_TOL * nV * pow(nA, k);
	}
	out->form_tol[0] = GB_STABILITY_FORM_TOL * nV;
	memcpy(out->Vdot, S[1], sizeof out->Vdot);
	out->minors[0] = out->V[0];
	out->minors[1] = out->V[0] * out->V[4] - out->V[1] * out->V[3];
	out->minors[2] = gb_stab_det(out->V);
	out->positive_definite = out->minors[0] > 0 && out->minors[1] > 0 && out->minors[2] > 0;
	out->paper_Vdot[0] = s * m->k1;
	out->paper_Vdot[8] = s * m->k2;
	for (k = 0; k < 9; k++)
		out->paper_residual = fmax(out->paper_residual,
					   fabs(out->Vdot[k] - out->paper_Vdot[k]) / (nV * nA));
	out->paper_holds = out->paper_residual <= GB_STABILITY_FORM_TOL;
	out->V3_y2 = S[3][4];
	out->paper_V3_y2 = gb_stab_paper_V3(m, mt, eq, s);
	rc = gb_stab_eig_sym(out->V, val, vec);
	if (rc == GB_OK) {
		memcpy(out->V_eig, val, sizeof val);
		rc = gb_stab_lyap_null(out);
	}
	if (rc == GB_OK && out->Vdot_sign != 0 && out->null_dim == 0)
		out->order = 1;
	for (k = 1; rc == GB_OK && out->null_dim > 0 && k <= GB_STABILITY_KMAX; k++) {
		rc = gb_stab_restricted_range(S[k], out->null_basis, out->null_dim,
					      out->range[k]);
		if (rc == GB_OK && out->order == 0 && k >= 2 &&
		    fmax(fabs(out->range[k][0]), fabs(out->range[k][1])) > out->form_tol[k])
			out->order = k;
	}
	if (rc != GB_OK)
		return gb_error_set(err, rc, "", "an eigen-solver failed on the Lyapunov forms "
				    "at equilibrium %d", eq);
	out->verdict = gb_stab_lyap_verdict(out, out->form_tol[0]);
	return GB_OK;
}

/* ---- Floquet multipliers -------------------------------------------------------- */

typedef struct gb_stab_lin {
	const gb_model *m;   /* borrowed */
	double x[3];         /* the equilibrium */
	double mt;           /* the constant torque holding it */
} gb_stab_lin;

/* Phi' = J(tau) Phi with J at the fixed equilibrium (the state never moves). */
static int gb_stab_lin_rhs(double t, const double *y, double *dy, void *params)
{
	const gb_stab_lin *l = params;
	double J[9];

	gb_model_jacobian(l->m, t, l->x, l->mt, J, NULL);
	gb_stab_mul(J, y, dy);
	return 0;
}

double gb_stability_growth(const gb_model *m, double mt)
{
	double T = gb_model_period(m), J[9], x[3], rho = 0;
	int eq, q;

	/* J is affine in g(tau) = 1 + gamma sin(eta tau), and the norm convex: its largest
	 * value is at an extreme of sin, tau = T/4 or 3T/4. */
	for (eq = 0; eq < GB_MODEL_NEQUILIBRIA; eq++) {
		gb_stability_equilibrium(mt, eq, x);
		for (q = 1; q <= 3; q += 2) {
			gb_model_jacobian(m, q * T / 4, x, mt, J, NULL);
			rho = fmax(rho, gb_stab_norm_inf(J));
		}
	}
	return rho * T;
}

static double gb_stab_trace_integral(const gb_model *m, const double x[3], double mt,
				     double T)
{
	double J[9], s = 0, h = T / GB_STAB_SIMPSON_PANELS;
	int i;

	for (i = 0; i <= 2 * GB_STAB_SIMPSON_PANELS; i++) {
		double w = (i == 0 || i == 2 * GB_STAB_SIMPSON_PANELS) ? 1 : (i % 2 ? 4 : 2);

		gb_model_jacobian(m, 0.5 * h * i, x, mt, J, NULL);
		s += w * (J[0] + J[4] + J[8]);
	}
	return s * h / 6;
}

/* Sort key of a multiplier kept as log modulus r and unit phase u. */
typedef struct gb_stab_mu {
	double r;      /* log |mu| */
	double u[2];   /* mu / |mu| */
} gb_stab_mu;

static int gb_stab_cmp_mu(const void *pa, const void *pb)
{
	const gb_stab_mu *a = pa, *b = pb;

	if (a->r != b->r)
		return a->r > b->r ? -1 : 1;
	if (a->u[1] != b->u[1])
		return a->u[1] > b->u[1] ? -1 : 1;
	return 0;
}

/* The dominant eigenvalue of e^ls a as (log modulus, phase), and all of a's. */
static gb_status gb_stab_dominant(const double a[9], double ls, gb_stab_mu *top,
				  double lam[3][2])
{
	gb_status rc = gb_stability_eigenvalues(a, lam);
	double best = -1, mod;
	int i, ib = 0;

	if (rc != GB_OK)
		return rc;
	for (i = 0; i < 3; i++) {
		mod = hypot(lam[i][0], lam[i][1]);
		/* ties (a conjugate pair): the positive imaginary part, for determinism */
		if (mod > best || (mod == best && lam[i][1] > lam[ib][1])) {
			best = mod;
			ib = i;
		}
	}
	if (!(best > 0) || !isfinite(best))
		return GB_ENONFINITE;
	top->r = log(best) + ls;
	top->u[0] = lam[ib][0] / best;
	top->u[1] = lam[ib][1] / best;
	return GB_OK;
}

static gb_stab_mu gb_stab_conj(gb_stab_mu z)
{
	z.u[1] = -z.u[1];
	return z;
}

/* The multipliers from M (scale lsM), M2 (scale ls2) and log det M (stability.h). */
static gb_status gb_stab_multipliers(const double M[9], double lsM, const double M2[9],
				     double ls2, double log_det, gb_floquet *out)
{
	gb_stab_mu mu[3], nu;
	double lam[3][2], lam2[3][2];
	gb_status rc = gb_stab_dominant(M, lsM, &mu[0], lam);
	int i;

	if (rc == GB_OK)
		rc = gb_stab_dominant(M2, ls2, &nu, lam2);
	if (rc != GB_OK)
		return rc;
	if (mu[0].u[1] != 0) {
		/* mu1 one of a conjugate pair: mu2 = conj mu1, mu3 = det / |mu1|^2 > 0 */
		mu[1] = gb_stab_conj(mu[0]);
		mu[2].r = log_det - 2 * mu[0].r;
		mu[2].u[0] = 1;
		mu[2].u[1] = 0;
	} else {
		/* mu1 = +-|mu1| real: mu2 = nu / mu1 (phase nu's times +-1); then mu3 =
		 * conj mu2 when nu is complex (mu2, mu3 a pair), else det / nu (real) */
		mu[1].r = nu.r - mu[0].r;
		mu[1].u[0] = nu.u[0] * mu[0].u[0];
		mu[1].u[1] = nu.u[1] * mu[0].u[0];
		if (nu.u[1] != 0) {
			mu[2] = gb_stab_conj(mu[1]);
		} else {
			mu[2].r = log_det - nu.r;
			mu[2].u[0] = nu.u[0];
			mu[2].u[1] = 0;
		}
	}
	qsort(mu, 3, sizeof mu[0], gb_stab_cmp_mu);
	for (i = 0; i < 3; i++) {
		double mod = exp(mu[i].r);

		out->mu[i][0] = mod * mu[i].u[0] + 0.0;
		out->mu[i][1] = mod * mu[i].u[1] + 0.0;
		out->direct[i][0] = exp(lsM) * lam[i][0];
		out->direct[i][1] = exp(lsM) * lam[i][1];
	}
	out->modulus_max = exp(mu[0].r);
	return GB_OK;
}

/* p <- e^-log(s) p with s its largest entry, *ls += log s. */
static gb_status gb_stab_normalise(double p[9], double *ls)
{
	double s = gb_stab_maxabs(p, 9);
	int i;

	if (!(s > 0) || !isfinite(s))
		return GB_ENONFINITE;
	for (i = 0; i < 9; i++)
		p[i] /= s;
	*ls += log(s);
	return GB_OK;
}

/* Integrate piece [t0, t1] from the identity into P. */
static gb_status gb_stab_piece(gb_ode *ode, double t0, double t1, double P[9])
{
	static const double ident[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 };
	gb_status rc = gb_ode_reset(ode, t0, ident);

	while (rc == GB_OK && gb_ode_t(ode) < t1)
		rc = gb_ode_step(ode, t1);
	if (rc == GB_OK)
		memcpy(P, gb_ode_x(ode), 9 * sizeof *P);
	return rc;
}

gb_status gb_stability_floquet(const gb_model *m, double mt, int eq,
			       const gb_floquet_opts *o, gb_progress_fn progress, void *ctx,
			       gb_floquet *out, gb_error *err)
{
	gb_stab_lin lin = { m, { 0, 0, 0 }, mt };
	gb_ode_system sys = { gb_stab_lin_rhs, 9, &lin, NULL, NULL };
	gb_ode_opts opts = { .rtol = o->rtol, .atol = o->rtol };
	double M[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 }, M2[9], P[9], C[9], lsM = 0, ls2 = 0;
	gb_ode *ode = NULL;
	gb_error local = { 0 };
	gb_status rc = GB_EINVAL;
	size_t k;

	if (err == NULL)
		err = &local;
	memset(out, 0, sizeof *out);
	memcpy(M2, M, sizeof M2);
	rc = gb_stability_torque_check(m, mt, err);
	if (rc != GB_OK)
		goto cleanup;
	rc = GB_EINVAL;
	gb_stability_equilibrium(mt, eq, lin.x);
	out->T = gb_model_period(m);
	out->growth = gb_stability_growth(m, mt);
	if (!(out->growth <= GB_STABILITY_GROWTH_MAX)) {
		gb_error_set(err, rc, "model", "the forced linearisation may grow by e^%.4g over "
			     "one period (rho T, rho = max ||J||), more than e^%g: shorten the "
			     "period (raise eta) or lower gamma", out->growth,
			     GB_STABILITY_GROWTH_MAX);
		goto cleanup;
	}
	if (o->method == NULL || !o->method->adaptive) {
		gb_error_set(err, rc, "integrator/method", "the Floquet computation needs an "
			     "adaptive method");
		goto cleanup;
	}
	out->pieces = (size_t)fmax(1.0, ceil(out->growth / GB_STAB_PIECE_GROWTH));
	ode = gb_ode_new(o->method, &sys, &opts, err);
	if (ode == NULL) {
		rc = err->code != GB_OK ? err->code : GB_ENOMEM;
		goto cleanup;
	}
	for (k = 0; k < out->pieces; k++) {
		double t0 = out->T * (double)k / (double)out->pieces;
		double t1 = k + 1 == out->pieces ? out->T
			    : out->T * (double)(k + 1) / (double)out->pieces;
		double d;

		rc = gb_stab_piece(ode, t0, t1, P);
		if (rc != GB_OK) {
			gb_error_set(err, rc, "", "the fundamental matrix failed on [%.6g, %.6g] "
				     "(%s)", t0, t1, gb_status_str(rc));
			goto cleanup;
		}
		d = gb_stab_det(P);
		rc = GB_ENONFINITE;
		if (!(d > 0) || !isfinite(d)) {
			gb_error_set(err, rc, "", "det Phi = %g <= 0 on [%.6g, %.6g]: the "
				     "integration lost the matrix", d, t0, t1);
			goto cleanup;
		}
		out->log_det += log(d);
		gb_stab_compound2(P, C);
		gb_stab_mul(P, M, M);
		gb_stab_mul(C, M2, M2);
		rc = gb_stab_normalise(M, &lsM);
		if (rc == GB_OK)
			rc = gb_stab_normalise(M2, &ls2);
		if (rc != GB_OK) {
			gb_error_set(err, rc, "", "the monodromy product left the doubles");
			goto cleanup;
		}
		if (progress != NULL && progress((double)(k + 1) / (double)out->pieces, ctx)) {
			rc = gb_error_set(err, GB_ECANCELED, "", "cancelled");
			goto cleanup;
		}
	}
	rc = gb_stab_multipliers(M, lsM, M2, ls2, out->log_det, out);
	if (rc != GB_OK) {
		gb_error_set(err, rc, "", "the eigenvalues of the monodromy matrix failed (%s)",
			     gb_status_str(rc));
		goto cleanup;
	}
	out->trace_integral = gb_stab_trace_integral(m, lin.x, mt, out->T);
	out->liouville_residual = fabs(expm1(out->log_det - out->trace_integral));
	out->verdict = out->modulus_max > 1 + GB_STABILITY_FLOQUET_TOL ? GB_VERDICT_UNSTABLE
		       : out->modulus_max < 1 - GB_STABILITY_FLOQUET_TOL ? GB_VERDICT_STABLE
		       : GB_VERDICT_MARGINAL;
	out->nfe = gb_ode_get_stats(ode)->nfe;
	out->steps = gb_ode_get_stats(ode)->accepted + gb_ode_get_stats(ode)->rejected;
cleanup:
	gb_ode_free(ode);
	return rc;
}
