/*
 * section.h: the stroboscopic (Poincare) section of one trajectory, tau = n T, and what
 * a bifurcation diagram needs from it: the section points after a transient, the
 * period on the section, and the winding of beta.
 *
 * Period: the smallest p in 1, 2, 3, ..., p_max with |P_{i+p} - P_i| < tol for every
 * pair of samples p apart over the whole sample (beta compared modulo 2 pi: a rotating
 * orbit advances beta by 2 pi w per period and is periodic only modulo 2 pi); 0 when
 * none. p_max = min(64, n / 2): a candidate is checked only when the samples hold at
 * least two repetitions of it (n >= 2 p), so that every point of one cycle is seen
 * again. Being the smallest, the period found has no divisor that also repeats. The
 * max-norm distance is in the state's units (rad, rad per tau unit). Cost: at most
 * n p_max distances, nothing beside the integration.
 *
 * Winding: (beta_m - beta_0) / (2 pi m), the mean turns of beta per period, over the
 * largest m <= n - 1 that is a multiple of the period found (m = n - 1 when none). At a
 * period p it is the fraction turns / p exactly (within tol / (2 pi p)), turns the whole
 * number of turns of beta over the p periods (beta_p - beta_0 = 2 pi turns + O(tol):
 * the increment over one forcing period depends on the state modulo 2 pi only, so it
 * is the same integer from every sample). The fraction is not reduced: 15 / 20 is a
 * period-20 orbit, 3 / 4 a period-4 one.
 *
 * The start's beta: integrated reduced modulo 2 pi (the flow is 2 pi periodic in beta),
 * the whole turns taken off added back to every sampled beta. A follow-mode branch
 * hands each value the previous one's last point, beta not wrapped, and on a rotating
 * branch beta grows by 2 pi a period: some 3.3e5 rad after 73 values of 728 periods,
 * where one ulp is 5.8e-11 rad, so every step's increment of beta was rounded to that
 * and the section points scattered by some 5e-7 about their cycle (at gamma 3.0656 on
 * R+, dop853 rtol 1e-8, 600 + 128 periods: period 8, lag-4 residual 4.6e-7, from the
 * state whose reduced beta gives period 4 with a residual of 1.3e-8, and 4 with 4.6e-8
 * after 3000 periods).
 *
 * Early end of the transient (settle_tol > 0, no torque): the transient is N =
 * transient_periods periods, but on a stable periodic orbit the section points have
 * settled long before (strong damping: some 5 to 20 periods near a period-1 or -2 orbit
 * of the paper's diagram). Two stages:
 *  1. A proposal (cheap, at every section time n < N): the first candidate p = 1, 2, ..,
 *     p_max (the sample's) with e_n = |P_n - P_{n-p}| < tol whose differences e_m over
 *     two windows of W = max(p, 6) periods, (n - 2W, n - W] and (n - W, n], with maxima
 *     E_a and E_b, decay per p periods by rho = (E_b / E_a)^(p / W) and bound the rest
 *     of the motion by B = E_b max(1, min(rho / (1 - rho), ceil((N - n) / p))) <=
 *     settle_tol. From then on p is the cycle tested, at the section times n' = n + (N -
 *     n) mod p + k p (N's phase of the cycle).
 *  2. The decision (the linear test, at those n'): the one-period Jacobians A_1 .. A_p of
 *     the run's own section points P_{n'-p} .. P_{n'-1} (the variational equations over
 *     one period each, dop853 at rtol 1e-9, computed once) give the p-period map's
 *     Jacobian M = A_p .. A_1. If any multiplier (eigenvalue of M) has |mu| >=
 *     GB_SECTION_SETTLE_MU = 0.9, the value is near a bifurcation (a period doubling has
 *     a multiplier near -1 at the lower period, +1 at p) and its whole transient runs.
 *     Else, with e = P_{n'} - P_{n'-p}, the p-map's fixed point x* (the cycle the full
 *     transient reaches) lies at delta_0 = P_{n'} - x* = e + (M - I)^-1 e to first order,
 *     and the sample would differ from the whole transient's by delta_j, delta_0 carried
 *     on by the A's over the sample_periods points; the transient ends at n' once e_{n'}
 *     < tol and max_j |delta_j| <= settle_tol (max norm, beta modulo 2 pi).
 * Why it cannot be fooled by a slowly decaying split: near a doubling, the orbit of
 * period q = p / 2 has a multiplier lambda near -1; points p apart then differ only by
 * (lambda^2 - 1) times the q-split, so stage 1's windows can see a settled p-cycle while
 * the q-split is still decaying (and stage 1 alone then reads period p where the whole
 * transient gives q; in the measurements, the period 8 read at gamma 3.0656 came from the
 * handoff's beta, above, and stage 1 matched the whole transient from the same start at
 * every value of the paper-size diagram). Stage 2 measures the contraction instead of estimating it from
 * differences: M's multiplier lambda^2 is near 1, which refuses the early end at once, and
 * below the cut (M - I)^-1 recovers the whole distance to the cycle, the q-split
 * included, whatever e's size. What is left is the second-order term of the
 * linearisation (of the size |delta|^2, with |delta| <= settle_tol) and the Jacobians'
 * error (1e-9 relative, amplified by (M - I)^-1, whose eigenvalues 1 / (mu - 1) are at
 * most 10 in modulus below the cut).
 * When it ends, the run samples from n' on, on the same steps, its betas advanced by 2 pi
 * turns (N - n') / p (the whole turns of one cycle, as the full transient would have
 * wound them). So the sample equals the full transient's within settle_tol, beyond the
 * scatter each sample has about the cycle (its residual). The check: the sample must
 * have a period q dividing p and repeat at p within max(4 E_b, settle_tol), E_b the
 * largest e over its last p periods; otherwise the value is integrated again with the
 * whole transient (res->settle_redone, both runs' cost counted). The Jacobians' cost is
 * counted in the stats (nfe, steps): on the paper-size diagram's branch from (1, 3, 0)
 * (taylor rtol 1e-6) 6.59 and 6.62 s of CPU against 6.48 and 6.57 s for stage 1 alone,
 * two interleaved runs each (a full transient: some 12 s). A torque is not T-periodic in general, so with one
 * the whole transient always runs.
 */
#ifndef GB_SECTION_H
#define GB_SECTION_H

#include "core/model.h"
#include "core/ode.h"
#include "core/status.h"
#include "core/torque.h"

#define GB_SECTION_PERIOD_MAX 64
#define GB_SECTION_TOL_DEFAULT 1e-6
#define GB_SECTION_SETTLE_MU 0.9   /* the early end's cut on the cycle's multipliers */

typedef struct gb_section_spec {
	gb_model model;                 /* parameters (checked) */
	double initial[3];              /* state at tau = 0 */
	long transient_periods;         /* periods dropped, >= 0 */
	long sample_periods;            /* section points kept, >= 1 */
	const gb_stepper_type *method;  /* integration method */
	gb_ode_opts ode;                /* its tolerances or step */
	gb_torque torque;               /* open-loop torque (zeroed: none) */
	double period_tol;              /* period detection tolerance (0: the default) */
	double settle_tol;              /* > 0: the transient may end early within it
					 * (above); 0: every transient period */
} gb_section_spec;

/* Why a sample has the period it has. */
typedef enum gb_section_reason {
	GB_SECTION_FOUND = 0,     /* a period p <= p_max repeats within tol */
	GB_SECTION_NONE,          /* no p in 1..p_max does: chaos, quasi-periodic motion, a
				   * period above p_max or a transient not settled (see
				   * the residual and best) */
	GB_SECTION_TOO_SHORT      /* n < 2: no period is detectable at all (p_max = 0) */
} gb_section_reason;

/* The classification of n section points. */
typedef struct gb_section_class {
	int period;               /* the smallest period, 1..p_max, or 0 */
	int period_max;           /* p_max = min(GB_SECTION_PERIOD_MAX, n / 2) */
	gb_section_reason reason; /* why period is what it is */
	double residual;          /* max distance at the period found; at 0, the smallest
				   * max distance over the candidates (how far from periodic) */
	int best;                 /* at 0, the candidate with that smallest distance (0 when
				   * none was checked); at a period, the period */
	long turns;               /* at a period p: turns of beta over p periods (the
				   * winding is turns / p); 0 at 0 */
} gb_section_class;

typedef struct gb_section_result {
	long n;                /* section points */
	double *x;             /* 3 n states at tau = (transient + k) T, k = 0..n-1, beta
				* not wrapped */
	double end[3];         /* the last of them (to start the next value of a sweep) */
	int period;            /* 1, 2, 3, ..., 64, or 0 (cls.period) */
	double period_tol;     /* the tolerance used */
	double residual;       /* max distance at the period found; at 0, the smallest max
				* distance over the candidates tried (cls.residual) */
	double winding;        /* mean turns of beta per period over the samples */
	gb_section_class cls;  /* the whole classification: p_max, reason, turns */
	gb_ode_stats stats;    /* cost and local errors */
	double wall_s;         /* wall time */
	long transient_used;   /* transient periods integrated: transient_periods, or fewer
				* when it ended early */
	int settle_period;     /* the p it ended early on (0: it did not) */
	int settle_redone;     /* 1: it ended early, the check failed, the whole transient
				* was run again */
	double settle_mu;      /* the spectral radius of the tested cycle's p-period map
				* (-1: none was tested) */
} gb_section_result;

/*
 * Integrate, sample, classify. Fills a caller-owned result (free with
 * gb_section_result_clear). Returns GB_OK, GB_EINVAL with err->field, GB_ECANCELED,
 * GB_ESTEP or GB_ENONFINITE (integration failure), GB_ENOMEM.
 */
gb_status gb_section_run(const gb_section_spec *s, gb_progress_fn progress, void *ctx,
			 gb_section_result *res, gb_error *err);
void gb_section_result_clear(gb_section_result *res);

/*
 * The classification step of gb_section_run, for section points integrated elsewhere
 * (the batched stepper, core/batch.h, gives the same points to the tolerance): from
 * res->x and res->n (>= 1) it fills end, period_tol (period_tol, or the default when
 * <= 0), cls, period, residual and winding; stats and wall_s are left alone. Pure.
 */
void gb_section_result_finish(gb_section_result *res, double period_tol);

/*
 * Classify n section points x (3 n doubles, beta not wrapped) at tolerance tol (see
 * above) into a caller-owned c; pure, allocates nothing, thread-safe.
 */
void gb_section_classify(const double *x, long n, double tol, gb_section_class *c);

/* The period of gb_section_classify, and its residual; pure. */
int gb_section_period(const double *x, long n, double tol, double *residual);

/* A stable name of a reason: "found", "none-up-to-limit", "sample-too-short". */
const char *gb_section_reason_str(gb_section_reason r);

#endif
