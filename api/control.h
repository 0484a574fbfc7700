/*
 * control.h: the parsed control job, shared by its spec (api/control_spec.c) and its
 * runs, target analysis and judgement (api/control.c). Private to api/.
 */
#ifndef GB_API_CONTROL_H
#define GB_API_CONTROL_H

#include "api/desc.h"

#define GB_CTL_NSTRATEGIES 6
#define GB_CTL_TORQUE_MAX 100.0   /* |torque|, amplitudes: far beyond J11 g (about 1.6) */
#define GB_CTL_GAIN_MAX 1000.0    /* |K| */
#define GB_CTL_SCAN_MAX 401       /* scan values */
#define GB_CTL_WORK_MAX 2e6       /* runs x (t_on + periods) periods of one job */
#define GB_CTL_STOPS_MAX 2e7      /* square-wave switches of one job */

/* Strategy types (gb_ctl_strategy_names order; core kind = type + 1). */
enum { GB_CTL_CONSTANT, GB_CTL_PERIODIC, GB_CTL_DITHER, GB_CTL_DELAYED, GB_CTL_ADAPTIVE,
       GB_CTL_BANG };

/* Scan parameters (gb_ctl_scan_names order). */
enum { GB_CTL_SP_VALUE, GB_CTL_SP_AMPLITUDE, GB_CTL_SP_OMEGA, GB_CTL_SP_PHASE,
       GB_CTL_SP_FREQUENCY, GB_CTL_SP_GAIN, GB_CTL_SP_DELAY, GB_CTL_SP_MEMORY,
       GB_CTL_SP_EPSILON, GB_CTL_SP_XS, GB_CTL_SP_THRESHOLD, GB_CTL_SP_NONE = -1 };

typedef struct gb_ctl_job {
	gb_model model;             /* the uncontrolled system */
	gb_torque torque;           /* model.torque (GB_TORQUE_NONE: none), in both runs */
	double initial[3];          /* state at tau = 0 of every run */
	long periods;               /* forcing periods after switch-on */
	long transient_periods;     /* of those, left to settle before the measured window */
	int exponent;               /* compute the largest exponents */
	int exp_method;             /* 0 tangent, 1 two trajectories (gb_control_exp_method) */
	/* the strategy: only the members of its type are read and written */
	int strategy;               /* GB_CTL_* */
	long t_on_periods;          /* switch-on, in periods from tau = 0 */
	double value;               /* constant torque */
	double amplitude;           /* periodic torque, dither */
	double omega, phase;        /* periodic torque */
	double frequency;           /* dither: cycles per tau unit */
	int where;                  /* dither: 0 nonlinearity, 1 torque */
	int averaged;               /* dither: the averaged system instead */
	double gain;                /* delayed feedback, bang-bang: K */
	double delay_periods;       /* delayed feedback, bang-bang: tau_d / T */
	double memory;              /* delayed feedback: R */
	int output;                 /* y = x[output] */
	int channel;                /* where u acts (gb_control_channel) */
	int adapt_parameter;        /* adaptive: gamma, k1, k2 */
	double epsilon;             /* adaptive: stiffness */
	int G;                      /* adaptive: the function of the error */
	double x_s;                 /* adaptive: desired value of y */
	int sampled;                /* adaptive: the law once per period */
	double threshold;           /* bang-bang: delta */
	double release;             /* bang-bang: off at release delta */
	int law;                    /* bang-bang: 0 the plain relay, 1 rates cancelled */
	/* delayed feedback's target */
	int has_target;             /* "target" given */
	int has_guess;              /* target.guess given (else the state at switch-on) */
	double guess[3];            /* ... */
	int target_q;               /* period q T */
	int target_winding_given;   /* target.winding given */
	long target_winding;        /* turns of beta per q T */
	double target_tol;          /* Newton tolerance */
	int target_max_iter;        /* Newton iterations */
	/* scan mode */
	int has_scan;               /* "scan" given */
	int scan_param;             /* GB_CTL_SP_* */
	double scan_from, scan_to;  /* the ends */
	long scan_count;            /* values */
	double scan_values[GB_CTL_SCAN_MAX]; /* made from the three */
	/* output */
	long max_points;            /* time history samples */
	long section_points;        /* last section points of each run */
	gb_integrator integ;        /* method and tolerances */
} gb_ctl_job;

extern const char *const gb_ctl_strategy_names[], *const gb_ctl_component_names[],
	*const gb_ctl_channel_names[], *const gb_ctl_where_names[],
	*const gb_ctl_adapt_parameter_names[], *const gb_ctl_G_names[],
	*const gb_ctl_scan_names[], *const gb_ctl_exp_method_names[],
	*const gb_ctl_bang_law_names[];

/* The rows of a strategy type. */
const gb_fdesc *gb_ctl_strategy_rows(int type);
/* The member of j that scan parameter sp sets. */
double *gb_ctl_scan_member(gb_ctl_job *j, int sp);
/* Validate root into spec (gb_kind.parse). */
int gb_ctl_parse(const json_t *root, void *spec, gb_problem *p);

#endif
