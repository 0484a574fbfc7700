/*
 * ihb.h: periodic solutions of period q T by the incremental harmonic balance method
 * (paper section 6), with alternating frequency-time evaluation.
 *
 * Unknowns. With w0 = eta / q (the base frequency) and L = 2 N + 1 coefficients per
 * component, laid out [a0, a1, b1, a2, b2, ..., aN, bN] for
 *   u(tau) = a0 + sum_j a_j cos(j w0 tau) + b_j sin(j w0 tau):
 *   x1 = u1(tau),  x2 = w w0 tau + u2(tau),  x3 = x2' = w w0 + u2'(tau),
 * w the winding (turns of beta per q T). x3 is not an unknown of its own: the middle
 * equation x2' = x3 is linear and is satisfied exactly by taking x3 as the derivative of
 * the series of x2 (this halves nothing in the physics and cuts the dense system from
 * 3 L to 2 L unknowns, a factor 3.4 in the LU work). tau = 0 is a section time.
 *
 * Residual (the paper's corrective vector). The Galerkin projection onto the L basis
 * functions of r1 = x1' - f1(x, tau) and r3 = x3' - f3(x, tau), evaluated on M >= 4 N
 * equally spaced samples over q T (M a power of two; GSL's radix-2 real FFT). Its
 * Jacobian is exact for that discrete residual: the time-domain Jacobian of the model
 * (gb_model_rhs_jac_g) is Fourier transformed, and the Galerkin matrix of multiplication
 * by g(tau) is assembled from g's coefficients up to harmonic 2 N (<= M / 2, hence
 * M >= 4 N). The incremental step solves the dense 2 L system by the blocked LU of
 * core/lu.h (LAPACK panels, OpenBLAS updates); a step that does not reduce the residual
 * is halved. Convergence: 2-norm of the residual <= tol.
 *
 * Truncation error (time-domain max-norm over the three components): "tail", from the
 * decay of the highest harmonics: the content of the last eighth of the harmonics plus
 * its geometric continuation with the ratio seen between the last two eighths (infinite
 * when they do not decay); and "halving", the max distance between the solution at N
 * and the one at N / 2 (-1 when N / 2 harmonics hold no solution near; an estimate of the N / 2 solution's error, so an upper bound of
 * the N solution's when the series converges).
 *
 * Stability: the monodromy along the solution (the variational equations integrated over
 * q T from the solution's state at tau = 0), its error against the multipliers of the
 * orbit refined by shooting from that state (Newton to 1e-11 on the q T map, the
 * independent reference; the distance of two sets of three is the max over the best
 * pairing), and Hill's method: the eigenvalues lambda of
 * the Hill matrix H[J] - D (3 (2 Nh + 1) square, Nh <= N harmonics) give multipliers
 * exp(lambda q T); of each family lambda + i k w0 the member with the smallest |Im| is
 * kept (families told apart by equal real parts and imaginary parts equal mod w0).
 * Those members are the eigenvalues nearest 0 of a well-resolved Hill matrix: above
 * 13 n^3 = 1e8 flops (n = 3 (2 Nh + 1) >= 198) they are found by shift-and-invert
 * Arnoldi (one cancellable LU, ~60 solves; ~1/10 of dgeev's time at the default 96
 * harmonics) and taken when the three families are stable between two checks; smaller
 * matrices from the whole spectrum (LAPACK dgeev). Either way they are reported only
 * when their real parts sum to the mean trace of the Jacobian (Liouville) within
 * 1e-2 (1 + |tr|); otherwise the Hill matrix is under-resolved (hill_resolved 0: no
 * Hill multipliers; raise hill_N, or trust the monodromy's).
 *
 * Cancel: progress is called between Newton steps, every 64 rows of the assemblies (the
 * Jacobian's and the Hill matrix's), between the pieces of the LU and its solves (~10 ms
 * each on one core at N = 2048, where one factorisation takes tens of seconds), every
 * GB_SHOOTING_CHECK_STEPS steps of the guess's, the monodromy's and the refinement's
 * integrations, and between the solves of
 * gb_ihb_run_auto and the points of the continuation; a nonzero return ends the call
 * with GB_ECANCELED within one such piece, and between Hill's Arnoldi steps and the
 * pieces of its LU. Not inside a whole-spectrum dgeev: only below 1e8 flops (a few ms).
 *
 * Thread-safety: no shared state (GSL's FFT tables are made per call).
 */
#ifndef GB_IHB_H
#define GB_IHB_H

#include "core/continuation.h"
#include "core/model.h"
#include "core/ode.h"
#include "core/status.h"
#include "core/torque.h"

#define GB_IHB_N_MAX 2048        /* harmonics */
#define GB_IHB_ITER_MAX 200      /* Newton iterations */
#define GB_IHB_HILL_N_MAX 256    /* harmonics of the Hill matrix */
/* Its default: the dense eigenvalue solve costs ~ (3 (2 Nh + 1))^3 (0.35 s at 96, 7 s at
 * 256) while the largest multiplier is already within a few per cent at 96. */
#define GB_IHB_HILL_N_DEFAULT 96

typedef struct gb_ihb_spec {
	gb_model model;                 /* parameters (checked) */
	int q;                          /* period q T, 1..64 */
	int N;                          /* harmonics kept, 1..GB_IHB_N_MAX */
	long winding;                   /* turns of beta per q T */
	const double *guess;            /* 2 * (2 guess_N + 1): u1 then u2, borrowed */
	int guess_N;                    /* harmonics in guess (padded or cut to N) */
	double tol;                     /* on the residual's 2-norm, > 0 */
	int max_iter;                   /* 1..GB_IHB_ITER_MAX */
	int oversample;                 /* M >= oversample N, >= 4 (0: 4) */
	int halving;                    /* 1: also solve at N / 2 first (error estimate, and
					 * its solution starts the N solve) */
	int no_stability;               /* 1: neither monodromy nor Hill (mult, hill zero) */
	int hill_N;                     /* harmonics of the Hill matrix (0: the default;
					 * never more than N) */
	int reference_solver;           /* 1: GSL's LU and eigenvalue solver (the former
					 * code, for the benchmark; its CBLAS calls now
					 * resolve to OpenBLAS); 0: LAPACK on OpenBLAS */
	const gb_stepper_type *method;  /* for the monodromy */
	gb_ode_opts ode;                /* its tolerances */
	gb_torque torque;               /* open-loop torque (zeroed: none), as
					 * gb_ihb_torque_check allows */
} gb_ihb_spec;

typedef struct gb_ihb_result {
	int q, N, M;                    /* as solved; M time samples */
	long winding;                   /* as given */
	double w0;                      /* base frequency eta / q */
	double *coef;                   /* 3 (2 N + 1): u1, u2, and x3 = x2' (whose a0 holds
					 * the rotation w w0) */
	double *section;                /* 3 q states at tau = n T, beta not wrapped */
	double residual;                /* 2-norm of the projected residual */
	double step;                    /* 2-norm of the last increment */
	int iterations;                 /* incremental steps (the N solve) */
	int iterations_total;           /* with the N / 2 solve */
	double tail;                    /* truncation estimate from the highest harmonics */
	double halving;                 /* max distance to the N / 2 solution (-1: none) */
	int period;                     /* minimal period of the section states in T
					 * (gb_shooting_min_period): q, or a divisor d of q when
					 * the solution is the d T orbit traversed q / d times */
	double mult[3][2];              /* monodromy multipliers, largest first */
	double hill[3][2];              /* Hill's multipliers, largest first */
	int hill_N;                     /* harmonics of the Hill matrix */
	int hill_arnoldi;               /* 1: its exponents by shift-and-invert Arnoldi, 0:
					 * from the whole spectrum (small matrices, the
					 * reference solver) */
	int hill_resolved;              /* 1: three exponents found whose real parts pass
					 * Liouville (below); 0: the Hill matrix is
					 * under-resolved (or Arnoldi did not settle): hill
					 * zeroed, hill_stable 0, hill_error -1: raise
					 * hill_N, or trust mult */
	double hill_liouville;          /* |sum of the real parts of Hill's exponents - the
					 * mean trace of the Jacobian| (0 for the exact
					 * exponents, by Liouville's formula; resolved needs
					 * <= 1e-2 (1 + |mean trace|)); -1 when no three
					 * exponents were found */
	double mult_error;              /* max |mu - mu_ref| of the monodromy's multipliers
					 * against mu_ref, those of the orbit refined by
					 * shooting from the section state (-1: the
					 * refinement failed) */
	double hill_error;              /* the same of Hill's (against the monodromy's
					 * when the refinement failed; -1 when unresolved) */
	double mult_ref[3][2];          /* mu_ref (zero when the refinement failed) */
	int stable;                     /* monodromy: every |mu| < 1 */
	int hill_stable;                /* Hill: every |mu| < 1 */
	unsigned long samples;          /* right-hand side and Jacobian evaluations */
	double wall_s;                  /* wall time, all of it */
	double wall_solve_s;            /* of it in the LU factorisations and solves */
	double wall_hill_s;             /* of it in Hill's eigenvalues */
	gb_ode_stats stats;             /* the monodromy integration */
} gb_ihb_result;

/*
 * The open-loop torque m(tau) of MODEL.md (core/torque.h) enters the residual through
 * its samples: f(x, tau) with m(t_k) at every sample time, the Jacobian unchanged in
 * form (m does not depend on x; it enters v, hence the beta-derivative's -f A'/A terms,
 * through the samples of f). Allowed: a constant (a constant term of v), and a periodic
 * A sin(omega tau + P) whose period divides q T, omega = k eta / q with k a whole
 * number <= N (harmonic k of the base w0 = eta / q: omega / eta = p / q' rational needs
 * q a multiple of q'). The orbit is that of the system with the torque acting at every
 * tau: a periodic orbit has no switch-on, so t_on is not used (the guess's trajectory,
 * the monodromy and the shooting reference all take the same always-on torque). A
 * square wave is refused (its harmonics do not end), as is a periodic torque whose
 * frequency ratio omega q / eta is not whole (irrational, or q too small).
 * GB_OK, or GB_EINVAL with err->field "torque/..." or "harmonics" and the reason;
 * *harmonic (may be NULL) gets k (0 for a constant).
 */
gb_status gb_ihb_torque_check(const gb_model *m, const gb_torque *torque, int q, int N,
			      long *harmonic, gb_error *err);

/*
 * Solve. Fills a caller-owned result (free with gb_ihb_result_clear, also after a
 * failure). Returns GB_OK; GB_EINVAL with err->field; GB_ENOCONV when max_iter steps did
 * not bring the residual to tol (the result holds the last iterate) or the matrix is
 * singular; GB_ECANCELED; GB_ENOMEM; an integration failure of the monodromy.
 */
gb_status gb_ihb_run(const gb_ihb_spec *s, gb_progress_fn progress, void *ctx,
		     gb_ihb_result *res, gb_error *err);
void gb_ihb_result_clear(gb_ihb_result *res);

/*
 * The automatic choice of N: solutions at growing N until the tail estimate meets
 * truncation_tol, then once more at that N with the halving estimate and stability.
 *
 * Each N is solved from the last solution found (of minimal period q) or, when there is
 * none or that Newton fails or lands on a shorter orbit (minimal period below q, the q T
 * equations also hold the shorter orbits traversed q / d times), from the guess itself.
 * A solution whose tail is above the tolerance gives the next N from the decay of its
 * harmonics: with the geometric ratio rho per harmonic fitted to the amplitudes of the
 * upper half (the largest over the three components, summed in blocks of N / 8), the
 * tail falls as rho^(7 N / 8) (the estimate's last eighth), so
 *   N' = N + (8 / 7) ln(truncation_tol / (3 tail)) / ln rho
 * (rounded up to a multiple of 8, at least 9 N / 8, at most 3 N); without a decay, or
 * when N failed, N' = 3 N / 2. The growth ends at N_max: GB_ENOCONV (err->field
 * "harmonics") when no N gave a solution of minimal period q, or "truncation_tol" when
 * the last one's tail is above the tolerance (the result then holds that solution).
 *
 * legacy: the former growth instead (x 3/2 from N0, each N from the last, stopping at
 * the first failure, shorter orbits accepted), kept for gimbal bench ihb.
 */
typedef struct gb_ihb_auto_spec {
	gb_ihb_spec base;               /* N, halving, no_stability are set here; guess,
					 * guess_N the guess */
	double truncation_tol;          /* > 0 */
	int N0, N_max;                  /* first and last N (N0 <= N_max <= GB_IHB_N_MAX) */
	int legacy;                     /* 1: the former growth (benchmark) */
} gb_ihb_auto_spec;

/* Fills res as gb_ihb_run; *trials the solves made (N values and restarts). */
gb_status gb_ihb_run_auto(const gb_ihb_auto_spec *s, gb_progress_fn progress, void *ctx,
			  gb_ihb_result *res, int *trials, gb_error *err);

/* The solution at time tau (any real) into x. */
void gb_ihb_eval(const gb_ihb_result *r, double tau, double x[3]);

/*
 * A guess from a trajectory: from x0 at tau = 0 over transient_periods T, then sampled
 * on M = 4 N (rounded up to a power of two) points over q T and transformed. coef gets
 * 2 (2 N + 1) values (u1, u2); *winding the whole turns of beta over the q T (rounded).
 * stats (may be NULL) is increased. progress (may be NULL) gets the fraction of the
 * integration done every GB_SHOOTING_CHECK_STEPS steps. Returns GB_OK, an integration
 * failure, GB_ENOMEM or GB_ECANCELED.
 */
gb_status gb_ihb_guess_trajectory(const gb_model *m, const double x0[3],
				  long transient_periods, int q, int N,
				  const gb_stepper_type *method, const gb_ode_opts *opts,
				  double *coef, long *winding, gb_ode_stats *stats,
				  gb_progress_fn progress, void *ctx, gb_error *err);

/* The same with the torque (NULL: none) acting at every tau (its t_on not used, as in
 * gb_ihb_run), stopping on its switches. */
gb_status gb_ihb_guess_trajectory_torque(const gb_model *m, const gb_torque *torque,
					 const double x0[3], long transient_periods, int q,
					 int N, const gb_stepper_type *method,
					 const gb_ode_opts *opts, double *coef, long *winding,
					 gb_ode_stats *stats, gb_progress_fn progress, void *ctx,
					 gb_error *err);

/*
 * Continuation on the IHB equations: the branch of the q T solution through the spec's
 * start followed in gamma by pseudo-arclength on y = (z, gamma), z the 2 (2 N + 1)
 * unknowns (u1, u2) at fixed N:
 *
 *   R(z, gamma) = 0                  (2 L, the Galerkin residual above)
 *   c . (y - y_pred) = 0             (the arclength row, c the unit tangent)
 *
 * with the exact Jacobian [dR/dz | dR/dgamma; c]: dR/dz as in gb_ihb_run, and
 * dR/dgamma = -P df/dgamma (gamma enters f only through the forcing, linearly), by one
 * dense LU (core/lu.h) per corrector iteration and one for the tangent ([dR; c_prev] t =
 * e_n).
 * Step control as in core/continuation.h: the same constants (largest step ds_max
 * (0: 0.05) in the coefficient-space 2-norm, grown by 1.5 after at most 3 corrector
 * iterations, shrunk by 0.6 after 6, halved on failure, when the tangent turns by more
 * than 25 degrees or |dgamma| exceeds dp_max (0: (to - from) / 25); a side ends at a
 * bound (put on it by a corrector at fixed gamma), after max_points or when the step
 * falls below 1e-7).
 *
 * Stability per point from the monodromy along the solution from its section state at
 * tau = 0 (as gb_ihb_run). Test functions det(Phi - I) and det(Phi + I) between
 * consecutive points; a sign change is located by the Illinois secant on the chord between
 * them, each trial corrected on the hyperplane through it normal to the chord, until the
 * crossing multiplier is within 1e-10 of +-1 (a multiplier through +1 is a fold when the
 * tangent's dgamma changes sign, else a branch point). No branch switching: the result
 * holds one branch (br[0], stored from its lower-arclength end), each point with its
 * tail estimate; tan holds only the dgamma component of the coefficient-space tangent;
 * maps counts monodromy integrations.
 *
 * Cost per point ~ 4 (2/3) (2 L + 1)^3 (about 0.5 s at N = 256, 0.07 s at 128).
 * Returns as gb_cont_run (the result, freed by gb_cont_result_clear, also after a failure;
 * GB_ENOCONV when the start does not converge). Thread-safety: as gb_ihb_run.
 */
struct gb_ihb_cont_snap;

typedef struct gb_ihb_cont_spec {
	gb_model model;                 /* parameters; gamma holds the start */
	double from, to;                /* bounds on gamma, from < to, the start inside */
	int q;                          /* period q T, 1..GB_CONT_Q_MAX */
	int N;                          /* harmonics, 1..GB_IHB_N_MAX */
	long winding;                   /* turns of beta per q T */
	const double *start;            /* 2 (2 N + 1): u1, u2 at the start (a solution or
					 * near one: corrected at fixed gamma first), borrowed */
	int max_points;                 /* per side, 2..GB_CONT_POINTS_MAX */
	double ds_max;                  /* largest arclength step (0: the default) */
	double dp_max;                  /* largest |dgamma| per step (0: (to - from) / 25) */
	double tol;                     /* corrector: max-norm of the Newton step, > 0 */
	int oversample;                 /* as in gb_ihb_spec (0: 4) */
	const gb_stepper_type *method;  /* for the monodromy */
	gb_ode_opts ode;                /* its tolerances */
	gb_torque torque;               /* open-loop torque (zeroed: none), as in
					 * gb_ihb_spec (gb_ihb_torque_check at N) */
	/* Checkpoints, as gb_cont_spec's (NULL: none): save at the start of every step
	 * along a side with the run's state; resume from one (the start is corrected
	 * again, the same bits, then the side under way goes on from the state). */
	void (*save)(const struct gb_ihb_cont_snap *snap, void *save_ctx);
	void *save_ctx;
	const struct gb_ihb_cont_snap *resume;
} gb_ihb_cont_spec;

/* The state of gb_ihb_cont_run at the start of a step along a side. */
typedef struct gb_ihb_cont_snap {
	int side;                       /* 0: the side from the start's tangent towards
					 * lower gamma, 1: the other (side 0 finished) */
	int np;                         /* points of the side under way, >= 1 */
	gb_cont_point *pts;             /* them (pts[0] the start) */
	int n0, e0;                     /* side 1: side 0's points and end */
	gb_cont_point *p0;              /* side 1: those n0 points (side 0: NULL) */
	size_t n;                       /* unknowns 2 (2 N + 1) + 1 */
	double *y, *t;                  /* the current point (z, gamma) and unit tangent */
	double ds;                      /* the next arclength step */
	int done;                       /* steps begun (progress) */
	int *bside;                     /* the side of each bifurcation found (res->nbif) */
	gb_cont_result *res;            /* the bifurcations and counters so far (no branch) */
} gb_ihb_cont_snap;

gb_status gb_ihb_cont_run(const gb_ihb_cont_spec *s, gb_progress_fn progress, void *ctx,
			  gb_cont_result *res, gb_error *err);

#endif
