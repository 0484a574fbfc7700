/*
 * continuation.h: branches of periodic orbits of period q T followed in one model
 * parameter p (gamma, or any field of gb_model) by pseudo-arclength continuation on the
 * shooting equations (core/shooting.h), with their stability, their folds and period
 * doublings, and branch switching at each period doubling onto the 2 q T orbit.
 *
 * Unknowns y = (x, p), x the orbit's state at tau = 0 (a section time). Equations
 *
 *   F(x, p) = P_p(x) - x - (0, 2 pi w, 0) = 0        (3, P_p the flow over q T)
 *   c . (y - y_pred) = 0                              (the arclength constraint)
 *
 * with w the winding per q T and c the unit tangent at the last point. The Jacobian
 * [Phi - I | dF/dp] takes Phi from the variational equations and dF/dp from central
 * differences of the flow in p (step 1e-5 max(1, |p|): truncation about 1e-10, the
 * integrator's noise about rtol / 1e-5 relative; only the rate of Newton and the tangent
 * depend on it, never the points, which solve F = 0 to tol). The tangent at a point is
 * the solution of [J; c_prev] t = e_4, normalised, hence oriented along the way so far.
 *
 * Step control: predictor y + ds t, Newton on the augmented 4 x 4 system to tol on the
 * max-norm of the step (at most 8 iterations); ds grows by 1.5 after a corrector of at
 * most 3 iterations, shrinks by 0.6 after 6 or more, and is halved on failure, when the
 * tangent turns by more than 25 degrees, or when |dp| exceeds (to - from) / 25 (so that two
 * crossings cannot fall into one step). A branch ends at a bound of [from, to] (the last
 * point is put on the bound by a natural-parameter corrector), after max_points points,
 * or when ds falls below 1e-7.
 *
 * Test functions between consecutive points: the oriented tangent's dp (a fold: the
 * branch turns back in p), det(Phi - I) (a real multiplier through +1; without the turn, a
 * branch point) and det(Phi + I) (a real multiplier through -1: a period doubling). A
 * sign change is located on the arclength by the Illinois secant on the determinant, each
 * trial point corrected on the hyperplane of the step, until the crossing multiplier is
 * within 1e-10 of +-1 (or the bracket is below 1e-13). Complex pairs leaving the unit
 * circle (Neimark-Sacker) are not located; the stability flag per point shows them.
 *
 * Branch switching at a period doubling of a q T branch (when 2 q <= max_q): the
 * doubled map has a pitchfork there whose new branch leaves along (v, 0), v the unit
 * eigenvector of the -1 multiplier. The 2 q T branch's first point is the bifurcation
 * itself (the q T orbit traversed twice); its second is corrected from x* + eps v at p*
 * on the hyperplane normal to (v, 0) (eps = 1e-3, then 3e-3 and 1e-2 when Newton lands on
 * the q T orbit); then it is followed away from the bifurcation like any branch, until
 * it comes back to the q T orbit traversed twice (the distance between its two halves
 * falls below 5 % of its largest, once that exceeded 1e-3: the next doubling of the
 * parent closes a bubble; followed further, the branch would run along the doubled
 * parent).
 *
 * The first branch is followed both ways from the start (the spec's model value of p),
 * up to max_points on each side, and stored from its lower-arclength end to its higher.
 *
 * Thread-safety: no shared state; distinct calls are independent.
 */
#ifndef GB_CONTINUATION_H
#define GB_CONTINUATION_H

#include "core/model.h"
#include "core/ode.h"
#include "core/status.h"
#include "core/torque.h"

#define GB_CONT_Q_MAX 16          /* longest period q T of any branch */
#define GB_CONT_BRANCH_MAX 8      /* branches (the first and the switched ones) */
#define GB_CONT_BIF_MAX 32        /* bifurcation points kept */
#define GB_CONT_POINTS_MAX 2000   /* max_points */

typedef enum gb_cont_bif_type {
	GB_CONT_FOLD = 1,             /* multiplier through +1, the branch turns in p */
	GB_CONT_PERIOD_DOUBLING,      /* multiplier through -1 */
	GB_CONT_BRANCH_POINT          /* multiplier through +1, no turn */
} gb_cont_bif_type;

typedef enum gb_cont_end {
	GB_CONT_END_START = 1,        /* a switched branch's first point (the bifurcation) */
	GB_CONT_END_BOUND,            /* reached from or to */
	GB_CONT_END_POINTS,           /* max_points */
	GB_CONT_END_STEP,             /* the step fell below its minimum */
	GB_CONT_END_REJOIN            /* a switched branch returns to its parent's orbit
				       * traversed twice (a period-doubling bubble closes) */
} gb_cont_end;

#define GB_CONT_DS_MAX_DEFAULT 0.05   /* the largest arclength step, by default */

struct gb_cont_snap;

typedef struct gb_cont_spec {
	gb_model model;                 /* parameters; the continued one holds the start */
	int parameter;                  /* index of the continued field (gb_model_field) */
	double from, to;                /* bounds on p, from < to, the start inside */
	int q;                          /* period of the start orbit, 1..GB_CONT_Q_MAX */
	long winding;                   /* its turns of beta per q T */
	double x0[3];                   /* its state at tau = 0, or near it (Newton at the
					 * fixed start value of p comes first) */
	int max_points;                 /* per branch and side, 2..GB_CONT_POINTS_MAX */
	int max_q;                      /* switch at period doublings up to period max_q T
					 * (q or less: no switching), <= GB_CONT_Q_MAX */
	double ds_max;                  /* largest arclength step (0: the default) */
	double tol;                     /* corrector: max-norm of the Newton step, > 0 */
	const gb_stepper_type *method;  /* for the flow and the variational equations */
	gb_ode_opts ode;                /* its tolerances */
	gb_torque torque;               /* open-loop torque (zeroed: none) in every map: it
					 * must repeat with q T from tau = 0 (core/shooting.h's
					 * gb_shooting_torque_fits), and a time-varying one
					 * rules out continuing in eta (T would move under it) */
	/* Checkpoints (NULL: none): save(snap, save_ctx) is called at the start of every
	 * step along a branch with the run's state (borrowed for the call; save must not
	 * change it, and decides itself, by its clock, whether to keep it). */
	void (*save)(const struct gb_cont_snap *snap, void *save_ctx);
	void *save_ctx;
	/* A state that save was given by an earlier run of this spec (NULL: start afresh):
	 * the run goes on from there to the result of an uninterrupted run, bit for bit
	 * (every flow is a pure function of its start, and the snapshot holds everything
	 * else: the branches so far, the step, the counters). Borrowed for the call. */
	const struct gb_cont_snap *resume;
} gb_cont_spec;

typedef struct gb_cont_point {
	double p;                       /* parameter value */
	double x[3 * GB_CONT_Q_MAX];    /* the q states at tau = n T, beta as integrated */
	double mult[3][2];              /* multipliers [re, im], by modulus, largest first */
	int stable;                     /* every |mu| < 1 */
	double s;                       /* arclength from the branch's start */
	double tan[4];                  /* unit tangent (dx, dp) in the branch's direction */
	double monodromy[9];            /* Phi(q T, 0), row-major */
	double det_minus;               /* det(Phi - I) */
	double det_plus;                /* det(Phi + I) */
	int iterations;                 /* corrector iterations */
	double tail;                    /* IHB continuation: the truncation estimate (tail);
					 * 0 on the shooting equations */
} gb_cont_point;

typedef struct gb_cont_branch {
	int q;                          /* period q T */
	long winding;                   /* turns per q T */
	int parent;                     /* bifurcation it was switched from, -1: the first */
	int n;                          /* points */
	gb_cont_point *pt;              /* n points along the arclength (malloc'd) */
	int end[2];                     /* gb_cont_end at pt[0] and at pt[n - 1] */
} gb_cont_branch;

typedef struct gb_cont_bif {
	int type;                       /* gb_cont_bif_type */
	int branch;                     /* branch it lies on */
	int between;                    /* between points between and between + 1 */
	gb_cont_point at;               /* the located point */
	double mult[2];                 /* the crossing multiplier [re, im] */
	double vec[3];                  /* its unit eigenvector (state components) */
	int child;                      /* branch switched onto there, -1: none */
	int iterations;                 /* secant steps of the location */
	int located;                    /* the crossing multiplier within 1e-6 of +-1 */
} gb_cont_bif;

typedef struct gb_cont_result {
	int nbranch;                    /* branches */
	gb_cont_branch br[GB_CONT_BRANCH_MAX];  /* br[0] the first */
	int nbif;                       /* bifurcations */
	gb_cont_bif bif[GB_CONT_BIF_MAX];       /* in the order found */
	int dropped;                    /* bifurcations or branches not kept (caps full) */
	unsigned long maps;             /* flow evaluations (with or without Phi) */
	gb_ode_stats stats;             /* integration cost */
	double wall_s;                  /* wall time */
} gb_cont_result;

/* Where a snapshot was taken. */
enum {
	GB_CONT_SNAP_DOWN = 0,        /* the first branch's side towards lower arclength */
	GB_CONT_SNAP_UP,              /* its other side (the lower one finished) */
	GB_CONT_SNAP_SWITCH           /* the branch switched at bifurcation bif_k */
};

/*
 * The state of a run at the start of a step along a branch: what gb_cont_spec.save is
 * given and .resume takes. In save's snapshot the pointers are the run's own; a resumed
 * snapshot is the caller's (api/ decodes one from bytes).
 */
typedef struct gb_cont_snap {
	int stage;                      /* GB_CONT_SNAP_* */
	int bif_k;                      /* SWITCH: the bifurcation switched at */
	int n;                          /* points of the side or branch under way, >= 1 */
	gb_cont_point *buf;             /* those points: DOWN, UP the side's from the start
					 * point; SWITCH the branch's after its first (its
					 * pt + 1; pt[0], the bifurcation, is in res) */
	double ds;                      /* the next arclength step */
	double half_max;                /* SWITCH: the largest half distance so far */
	long done, budget;              /* points made and allowed (progress) */
	int nd, ed;                     /* UP: the lower side's points and end */
	int b1;                         /* UP: the bifurcations found by then */
	gb_cont_point *dn;              /* UP: those nd points (DOWN, SWITCH: NULL) */
	gb_cont_result *res;            /* found so far: the branches (DOWN, UP: br[0]
					 * without points; SWITCH: the one under way with
					 * n = 0 and n + 1 points in pt), the bifurcations
					 * and the counters (maps, stats) */
} gb_cont_snap;

/*
 * Follow the branches. Fills a caller-owned result (free with gb_cont_result_clear, also
 * after a failure; it then holds what was found). Returns GB_OK; GB_EINVAL with
 * err->field for a bad spec; GB_ENOCONV when Newton at the start does not converge;
 * GB_ECANCELED; GB_ENOMEM; an integration failure at the start. Failures along a branch
 * shrink the step and at worst end the branch (GB_CONT_END_STEP), never the run.
 * progress is called once per point with a rough fraction of max_points used.
 */
gb_status gb_cont_run(const gb_cont_spec *s, gb_progress_fn progress, void *ctx,
		      gb_cont_result *res, gb_error *err);
void gb_cont_result_clear(gb_cont_result *res);

/* "fold", "period_doubling", "branch_point"; "end" names: "start", "bound", ... */
const char *gb_cont_bif_name(int type);
const char *gb_cont_end_name(int end);

#endif
