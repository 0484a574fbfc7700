/*
 * section.h: the stroboscopic (Poincare) section of one trajectory, tau = n T, and what
 * a bifurcation diagram needs from it: the section points after a transient, the
 * period on the section, and the winding of beta.
 *
 * Period: the smallest p in 1, 2, 4, ..., 64 with |P_{i+p} - P_i| < tol for every pair
 * of samples (beta compared modulo 2 pi: a rotating orbit advances beta by 2 pi w per
 * period and is periodic only modulo 2 pi), checked only when the samples hold at least
 * two repetitions of p (n >= 2 p); 0 when none. The max-norm distance is in the state's
 * units (rad, rad per tau unit).
 *
 * Winding: (beta_m - beta_0) / (2 pi m), the mean turns of beta per period, over the
 * largest m <= n - 1 that is a multiple of the period found (m = n - 1 when none).
 */
#ifndef GB_SECTION_H
#define GB_SECTION_H

#include "core/model.h"
#include "core/ode.h"
#include "core/status.h"
#include "core/torque.h"

#define GB_SECTION_PERIOD_MAX 64
#define GB_SECTION_TOL_DEFAULT 1e-6

typedef struct gb_section_spec {
	gb_model model;                 /* parameters (checked) */
	double initial[3];              /* state at tau = 0 */
	long transient_periods;         /* periods dropped, >= 0 */
	long sample_periods;            /* section points kept, >= 1 */
	const gb_stepper_type *method;  /* integration method */
	gb_ode_opts ode;                /* its tolerances or step */
	gb_torque torque;               /* open-loop torque (zeroed: none) */
	double period_tol;              /* period detection tolerance (0: the default) */
} gb_section_spec;

typedef struct gb_section_result {
	long n;                /* section points */
	double *x;             /* 3 n states at tau = (transient + k) T, k = 0..n-1, beta
				* not wrapped */
	double end[3];         /* the last of them (to start the next value of a sweep) */
	int period;            /* 1, 2, 4, ..., 64, or 0 */
	double period_tol;     /* the tolerance used */
	double residual;       /* max distance at the period found; at 0, the smallest max
				* distance over the candidates tried (how far from periodic) */
	double winding;        /* mean turns of beta per period over the samples */
	gb_ode_stats stats;    /* cost and local errors */
	double wall_s;         /* wall time */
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
 * The period of n section points x (3 n doubles) at tolerance tol (see above), and the
 * residual; pure.
 */
int gb_section_period(const double *x, long n, double tol, double *residual);

#endif
