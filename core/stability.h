/*
 * stability.h: local stability of the equilibria (0, 0, 0) (inverted) and (0, pi, 0)
 * (hanging), three ways (the paper's section 3 and its check):
 *
 *   gb_stability_eigen     eigenvalues of the unforced linearisation y' = A y, A the
 *                          Jacobian at gamma = 0
 *   gb_stability_lyapunov  the paper's quadratic Lyapunov function V, its derivative along
 *                          y' = A y, the higher derivatives on the set {Vdot = 0}, and the
 *                          verdict that argument gives
 *   gb_stability_floquet   the multipliers of the forced linearisation y' = J(tau) y, which
 *                          is T-periodic (T = 2 pi / eta): the equilibria stay equilibria
 *                          under the support vibration since sin x2 = 0 there
 *
 * A constant torque m (MODEL.md's v = ... - J11 m; the argument mt below, 0 for none)
 * moves the equilibria: x1 = x3 = 0 and v = J11 (g(tau) sin beta - m) = 0. With
 * gamma = 0 that is sin beta = m: for |m| <= 1 the inverted one at beta = asin m and the
 * hanging one at pi - asin m (they meet at pi / 2 when |m| = 1: a saddle-node, the
 * linearisation then singular). With the support vibrating (gamma != 0) no constant beta
 * meets (1 + gamma sin(eta tau)) sin beta = m at every tau unless m = 0: every function
 * here then refuses (GB_EINVAL, gb_stability_torque_check); the torqued system's periodic
 * orbits are harmonic balance's (core/ihb.h) and shooting's. The energy with the torque's
 * potential, E_m = E + J11 m beta, has dE_m/dtau = -k1 x1^2 - k2 x3^2 (gamma = 0), so the
 * Lyapunov argument below carries over with V the quadratic part of +-E_m at beta*.
 *
 * Conventions: a quadratic form q is stored as a symmetric row-major 3x3 matrix S with
 * q(y) = y^T S y. Complex numbers are pairs {re, im}.
 *
 * Tolerances (each verdict states the test that decided it):
 *   eigenvalues: marginal when |re| <= GB_STABILITY_EIG_TOL (1 + |lambda|)
 *   multipliers: marginal when | |mu| - 1 | <= GB_STABILITY_FLOQUET_TOL
 *   quadratic forms: an eigenvalue of a form of derivative order k counts as zero when
 *     |e| <= GB_STABILITY_FORM_TOL ||V|| ||A||^k (max-abs norms of the matrices)
 *
 * All functions are pure (no global state, no printing) and thread-safe. They allocate
 * only temporary workspace (GSL's eigen-solvers, the Floquet integrator), freed before
 * they return; GB_ENOMEM when that fails.
 */
#ifndef GB_STABILITY_H
#define GB_STABILITY_H

#include <stddef.h>

#include "core/model.h"
#include "core/ode.h"
#include "core/status.h"

#define GB_STABILITY_EIG_TOL 1e-12
#define GB_STABILITY_FLOQUET_TOL 1e-8
#define GB_STABILITY_FORM_TOL 1e-10
/* Highest derivative of V examined on the set {Vdot = 0}. */
#define GB_STABILITY_KMAX 5
/*
 * Largest growth bound rho T accepted for a Floquet computation (rho = max over tau of
 * ||J(tau)||_inf, so every multiplier lies in [e^-rho T, e^rho T]): 700 keeps every
 * multiplier a normal double and bounds the work (about 3 rho T steps, measured).
 */
#define GB_STABILITY_GROWTH_MAX 700.0

typedef enum gb_verdict {
	GB_VERDICT_STABLE = -1,    /* every eigenvalue (multiplier) strictly inside */
	GB_VERDICT_MARGINAL = 0,   /* on the boundary within the tolerance */
	GB_VERDICT_UNSTABLE = 1    /* one strictly outside */
} gb_verdict;

/* "stable", "marginal", "unstable". */
const char *gb_verdict_name(gb_verdict v);

/*
 * GB_OK when the constant torque mt leaves the two equilibria (above); GB_EINVAL with
 * err->field "torque" (gamma != 0, mt != 0) or "torque/value" (|mt| > 1, not finite)
 * and the reason.
 */
gb_status gb_stability_torque_check(const gb_model *m, double mt, gb_error *err);

/* The equilibrium eq (0: inverted, beta = asin mt; 1: hanging, pi - asin mt) held by the
 * constant torque mt (|mt| <= 1; 0 gives (0, 0, 0) and (0, pi, 0)). */
void gb_stability_equilibrium(double mt, int eq, double x[3]);

/* ---- 1. the unforced linearisation ---------------------------------------------- */

typedef struct gb_stability_eigen {
	double A[9];          /* Jacobian at the equilibrium with gamma = 0, row-major */
	double lambda[3][2];  /* eigenvalues, real part descending, then imaginary descending */
	double max_re;        /* largest real part */
	double margin;        /* GB_STABILITY_EIG_TOL (1 + |lambda|) of that eigenvalue */
	gb_verdict verdict;   /* max_re < -margin: stable; > margin: unstable; else marginal */
} gb_stability_eigen;

/*
 * Equilibrium eq (0: (0, 0, 0), 1: (0, pi, 0), moved by the torque mt) of a model that
 * passed gb_model_check (m->gamma is ignored unless mt != 0). Returns GB_OK, GB_EINVAL
 * (gb_stability_torque_check), or GB_ENOCONV when GSL's QR does not converge.
 */
gb_status gb_stability_eigen_run(const gb_model *m, double mt, int eq,
				 gb_stability_eigen *out, gb_error *err);

/* Eigenvalues of the real 3x3 matrix a (row-major), sorted as above (GSL's
 * gsl_eigen_nonsymm with balancing). GB_OK, GB_ENOMEM or GB_ENOCONV. */
gb_status gb_stability_eigenvalues(const double a[9], double lambda[3][2]);

/* ---- 2. the paper's Lyapunov function ------------------------------------------- */

typedef enum gb_lyapunov_verdict {
	GB_LYAP_INCONCLUSIVE = 0,
	GB_LYAP_ASYMPTOTICALLY_STABLE,
	GB_LYAP_UNSTABLE
} gb_lyapunov_verdict;

/* "inconclusive", "asymptotically stable", "unstable". */
const char *gb_lyapunov_verdict_name(gb_lyapunov_verdict v);

typedef struct gb_lyapunov_check {
	double A[9];            /* the unforced linearisation (as gb_stability_eigen.A) */
	double V[9];            /* the paper's V(y) = y^T V y */
	double minors[3];       /* leading principal minors of V (Sylvester's criterion) */
	int positive_definite;  /* 1 when all three minors are > 0 */
	double V_eig[3];        /* eigenvalues of V, ascending */
	double Vdot[9];         /* dV/dtau along y' = A y: V A + A^T V */
	double Vdot_eig[3];     /* its eigenvalues, ascending */
	double paper_Vdot[9];   /* the paper's claim: diag(-k1, 0, -k2) at (0, pi, 0),
				 * diag(k1, 0, k2) at (0, 0, 0) (also with a torque:
				 * dE_m/dtau is the same) */
	double paper_residual;  /* max |Vdot - paper_Vdot| / (||V|| ||A||) */
	int paper_holds;        /* paper_residual <= GB_STABILITY_FORM_TOL */
	int Vdot_sign;          /* -1 negative semidefinite, +1 positive semidefinite, 0 neither
				 * (a zero form counts as -1) */
	size_t null_dim;        /* dimension of {Vdot = 0} (semidefinite forms only), 0..3 */
	double null_basis[3][3];/* orthonormal basis of that set, null_dim rows (each with
				 * its largest-magnitude component positive) */
	/*
	 * On that set, the k-th derivative V^(k)(y) = y^T S_k y with S_0 = V,
	 * S_{k+1} = S_k A + A^T S_k: range[k] = [min, max] eigenvalue of S_k restricted to
	 * the set (k = 1..GB_STABILITY_KMAX; index 0 unused, zero).
	 */
	double range[GB_STABILITY_KMAX + 1][2];
	int order;              /* the first k with a non-zero restriction, 0 if none up to
				 * KMAX (or null_dim = 0: order 1, Vdot definite) */
	double form_tol[GB_STABILITY_KMAX + 1]; /* the zero threshold used at each order */
	double V3_y2;           /* S_3[1][1]: V''' = V3_y2 y2^2 on the line y1 = y3 = 0 */
	double paper_V3_y2;     /* the paper's value, -+2 (k1 J13^2 + k2 J33^2) (a J11)^2
				 * (minus at pi, plus at 0), with m g0 h = J11; with a
				 * torque its closed form -+2 (k1 B^2 + k2 K^2)
				 * (J11 cos beta* / A)^2 at beta* */
	gb_lyapunov_verdict verdict;
} gb_lyapunov_check;

/*
 * The paper's V at equilibrium eq (see stability.c for the derivation; with the torque
 * mt, the quadratic part of +-E_m there), checked as described above. Returns GB_OK,
 * GB_EINVAL (gb_stability_torque_check), or GB_ENOCONV when an eigen-solver fails.
 */
gb_status gb_stability_lyapunov(const gb_model *m, double mt, int eq,
				gb_lyapunov_check *out, gb_error *err);

/*
 * The paper's V matrix at equilibrium eq (V(y) = y^T V y); with the torque mt (|mt| <= 1)
 * V = s (1/2 K y1^2 + 1/2 J11 y3^2 - B y1 y3 - 1/2 J11 cos(beta*) y2^2), K, B at beta*,
 * s = +1 hanging, -1 inverted: the paper's at mt = 0.
 */
void gb_stability_paper_V(const gb_model *m, double mt, int eq, double V[9]);

/* ---- 3. Floquet multipliers of the forced linearisation ------------------------- */

typedef struct gb_floquet_opts {
	const gb_stepper_type *method; /* an adaptive method (dop853, dopri5) */
	double rtol;                   /* relative tolerance; atol = rtol (the pieces start at
					* the identity, so entries are O(1)) */
} gb_floquet_opts;

typedef struct gb_floquet {
	double T;                /* period 2 pi / eta */
	double growth;           /* rho T, see GB_STABILITY_GROWTH_MAX */
	size_t pieces;           /* sub-intervals of [0, T], each integrated from I */
	double mu[3][2];         /* multipliers, modulus descending (a conjugate pair:
				  * positive imaginary part first) */
	double modulus_max;      /* |mu[0]| */
	gb_verdict verdict;      /* modulus_max < 1 - tol: stable; > 1 + tol: unstable */
	double direct[3][2];     /* eigenvalues of the product matrix M itself, for
				  * comparison (inaccurate for the small ones when M is
				  * ill-conditioned) */
	double log_det;          /* sum over pieces of log det Phi_k: log det M */
	double trace_integral;   /* integral of trace J over [0, T], Simpson (64 panels) */
	double liouville_residual; /* |exp(log_det - trace_integral) - 1| */
	unsigned long nfe;       /* RHS evaluations */
	unsigned long steps;     /* accepted + rejected steps */
} gb_floquet;

/* rho T for the equilibria of m held by the torque mt (the same for both at mt = 0):
 * the work and range bound. */
double gb_stability_growth(const gb_model *m, double mt);

/*
 * The monodromy matrix M = Phi(T) of y' = J(tau) y at equilibrium eq (held by the
 * constant torque mt: then gamma = 0, J constant and M = expm(A T)), integrated in
 * pieces (each growing by at most e^2), as the products M = Phi_N ... Phi_1,
 * M2 = C2(Phi_N) ... C2(Phi_1) (second compound matrices, Cauchy-Binet) and
 * det M = prod det Phi_k, all kept with a separate log scale. The multipliers:
 * mu1 = the dominant eigenvalue of M, mu1 mu2 = the dominant eigenvalue of M2,
 * mu3 = det M / (mu1 mu2): each accurate relative to itself, where the eigenvalues of
 * M alone lose the small multipliers to rounding once M is ill-conditioned.
 *
 * Returns GB_OK; GB_EINVAL (gb_stability_torque_check; err->field "model") when growth > GB_STABILITY_GROWTH_MAX
 * or the method is not adaptive; GB_ECANCELED; GB_ENOMEM; GB_ESTEP / GB_ENONFINITE
 * from the integrator; GB_ENOCONV from the eigen-solver. progress is called once per
 * piece with the fraction of the period done.
 */
gb_status gb_stability_floquet(const gb_model *m, double mt, int eq,
			       const gb_floquet_opts *o, gb_progress_fn progress, void *ctx,
			       gb_floquet *out, gb_error *err);

#endif
