/*
 * model.h: the rigid body on a two-axis joint with a vibrating support (MODEL.md).
 *
 * State x = (x1, x2, x3) = (alpha_dot, beta, beta_dot), dimensionless time tau.
 *
 *   K(b) = J22 sin^2 b + J33 cos^2 b - J23 sin 2b       B(b) = J12 sin b + J13 cos b
 *   Z(b) = (J22 - J33) sin 2b - 2 J23 cos 2b = K'(b)    J(b) = J12 cos b - J13 sin b = B'(b)
 *   A(b) = J11 K(b) - B(b)^2 > 0
 *   u = -Z x1 x3 + J x3^2 - k1 x1
 *   v = 1/2 Z x1^2 + J11 g(tau) sin x2 - k2 x3 - J11 m,     g(tau) = 1 + gamma sin(eta tau)
 *   x1' = (J11 u + B v) / A,   x2' = x3,   x3' = (K v + B u) / A
 *
 * m is a control torque on the beta axis (0 for the free system). Invariants:
 *   p = K x1 - B x3,  dp/dtau = -k1 x1 (so conserved when k1 = 0, whatever else);
 *   E = 1/2 K x1^2 + 1/2 J11 x3^2 - B x1 x3 + J11 (1 + cos x2), conserved when
 *       k1 = k2 = gamma = 0 and m = 0.
 *
 * Every function here is pure: no allocation, no global state, thread-safe.
 */
#ifndef GB_MODEL_H
#define GB_MODEL_H

#include "core/status.h"

typedef struct gb_model {
	double J11;    /* axial moment of inertia about the beta (x1 body) axis, scaled */
	double J12;    /* product of inertia x1 x2 (enters [J] with a minus sign) */
	double J13;    /* product of inertia x1 x3 */
	double J22;    /* axial moment of inertia, x2 body axis */
	double J23;    /* product of inertia x2 x3 */
	double J33;    /* axial moment of inertia, x3 body axis */
	double k1;     /* damping of the alpha axis (k1 / omega_n), >= 0 */
	double k2;     /* damping of the beta axis (k2 / omega_n), >= 0 */
	double gamma;  /* amplitude of the support's vibrating acceleration, in g0 */
	double eta;    /* forcing frequency omega / omega_n, > 0 */
} gb_model;

/* Names of the fields in struct order, for parsers and messages (GB_MODEL_NFIELDS of them). */
#define GB_MODEL_NFIELDS 10
extern const char *const gb_model_field_names[GB_MODEL_NFIELDS];
/* Pointer to the field with index i (0..GB_MODEL_NFIELDS-1) of m. */
double *gb_model_field(gb_model *m, int i);

/* The paper's parameters (section 4) with gamma = 2.7. */
void gb_model_init_paper(gb_model *m);

/*
 * Check the physics: finite values of magnitude at most GB_MODEL_VALUE_MAX; the inertia tensor
 * [[J11,-J12,-J13],[-J12,J22,-J23],[-J13,-J23,J33]] positive definite with principal
 * moments obeying the triangle inequality; A(beta) > 0 for every beta; k1, k2 >= 0;
 * eta > 0. Returns GB_OK or GB_EINVAL with err->field = "model/<name>" (or "model" when
 * no single field is to blame) and a message.
 */
gb_status gb_model_check(const gb_model *m, gb_error *err);

/* Largest magnitude accepted for a parameter, and for the rates x1, x3 of a state. */
#define GB_MODEL_VALUE_MAX 1e6
/* Largest |beta| accepted: beyond it sin(beta) has lost too many digits to rounding. */
#define GB_MODEL_BETA_MAX 1e9

/*
 * Check a state for a model that passed gb_model_check: finite, |x1|, |x3| <=
 * GB_MODEL_VALUE_MAX, |x2| <= GB_MODEL_BETA_MAX, and a finite right-hand side at tau = 0.
 * err->field is "<prefix>/<i>" for a bad component (prefix e.g. "initial").
 */
gb_status gb_model_check_state(const gb_model *m, const double x[3], const char *prefix,
			       gb_error *err);

/* Principal moments of inertia, ascending. Returns GB_OK, or GB_EINVAL when not finite. */
gb_status gb_model_principal_moments(const gb_model *m, double out[3]);

/* Minimum of A(beta) over beta, in closed form: A = c0 + c1 cos 2b + s1 sin 2b. */
double gb_model_A_min(const gb_model *m);

/* Forcing period T = 2 pi / eta. */
double gb_model_period(const gb_model *m);

/* Functions of beta, all at once (one sincos). */
typedef struct gb_beta_fns {
	double K, B, Z, J, A;   /* as above */
	double dZ;              /* Z'(b) = 2 (J22 - J33) cos 2b + 4 J23 sin 2b */
	double dA;              /* A'(b) = J11 Z - 2 B J */
	double s, c;            /* sin b, cos b */
} gb_beta_fns;
void gb_model_beta_fns(const gb_model *m, double beta, gb_beta_fns *f);

/*
 * Right-hand side at time tau with control torque value mtorque. Never fails for a
 * model that passed gb_model_check (A > 0); non-finite input gives non-finite output.
 */
void gb_model_rhs(const gb_model *m, double tau, const double x[3], double mtorque,
		  double dx[3]);

/*
 * The same with the gravity factor g = 1 + gamma sin(eta tau) given (from a gb_forcing).
 */
void gb_model_rhs_g(const gb_model *m, double g, const double x[3], double mtorque,
		    double dx[3]);

/*
 * sin(eta tau) at the nearby times of the stages of one step, for the price of one
 * sincos per step: a base time with its sine and cosine, and angle addition with Taylor
 * polynomials of the offset d = eta (tau - base) while |d| <= 1/8 (their truncation,
 * d^11 / 11!, is below 1e-18). Accurate to a few ulp. One per integration; not shared
 * between threads.
 */
typedef struct gb_forcing {
	double eta;      /* the forcing frequency */
	double t0;       /* base time */
	double s0, c0;   /* sin and cos of eta t0 */
	int valid;       /* the base is set */
} gb_forcing;

void gb_forcing_init(gb_forcing *f, double eta);
double gb_forcing_sin(gb_forcing *f, double t);

/*
 * Jacobian df/dx (row-major 3x3, jac[3*i + j] = d f_i / d x_j) at (tau, x) with a
 * constant torque value mtorque (a torque that depends on the state adds its own terms),
 * and optionally (dgamma != NULL) df/dgamma.
 */
void gb_model_jacobian(const gb_model *m, double tau, const double x[3], double mtorque,
		       double jac[9], double dgamma[3]);

/*
 * The right-hand side and the Jacobian at once (one sincos of beta), with the gravity
 * factor g = 1 + gamma sf and sf = sin(eta tau) given (from a gb_forcing).
 */
void gb_model_rhs_jac_g(const gb_model *m, double g, double sf, const double x[3],
			double mtorque, double dx[3], double jac[9], double dgamma[3]);

/*
 * Taylor coefficients of the solution through (tau, x) up to `order` (1 ..
 * GB_MODEL_SERIES_MAX_ORDER): coef[3 k + i] = x_i^(k)(tau) / k!, by automatic
 * differentiation of the right-hand side: sin and cos of beta and of 2 beta by their
 * coupled recurrences, products by Cauchy convolutions, the division by A by the
 * division recurrence, sin(eta tau) as its known series. mq holds the Taylor
 * coefficients of the torque m at tau (order + 1 of them), NULL for m = 0. O(order^2)
 * operations, no allocation (work arrays on the stack).
 */
#define GB_MODEL_SERIES_MAX_ORDER 40
void gb_model_series(const gb_model *m, double tau, const double x[3], const double *mq,
		     int order, double *coef);

/* Invariants of the free system (see above). */
double gb_model_momentum(const gb_model *m, const double x[3]);
double gb_model_energy(const gb_model *m, const double x[3]);

/* The equilibria (0, 0, 0) (inverted, beta = 0) and (0, pi, 0) (hanging). */
#define GB_MODEL_NEQUILIBRIA 2
void gb_model_equilibrium(int i, double x[3]);

#endif
