/*
 * ihb.c: the ihb job: one periodic solution of period q T by incremental harmonic
 * balance (core/ihb.h) or by shooting (core/shooting.h), with its stability.
 *
 * Its fields: gb_ihb_rows below (`gimbal fields ihb`).
 *
 * The guess: the trajectory from initial over q T after transient_periods, Fourier
 * transformed; with "guess":"shooting" first Newton on the stroboscopic map from there
 * (the way to an unstable orbit); or the given coefficients (x2's periodic part; x3 is
 * x2's derivative), also as "from_job": an earlier ihb job's id (api/job.c replaces it by
 * that job's coefficients, q and winding before this parser sees the spec). One task:
 * the solution is one Newton iteration, not a sweep.
 *
 * With "continuation": after the solution, its branch in the parameter by pseudo-arclength
 * continuation on the shooting equations (core/continuation.h), from the solution's
 * section point at the model's value of the parameter both ways to from and to, with the
 * folds and period doublings on it and the branches switched onto at each period doubling
 * up to period max_period T. Results: "branch" (the first), "branches" (the switched
 * ones) and "bifurcations", whose "branch" and "switched_to" count the first branch as 0
 * and branches[k] as k + 1. Still one task: each branch starts where another ends.
 * With "on":"ihb" (method ihb, parameter gamma only) the branch is continued on the IHB
 * equations instead (gb_ihb_cont_run: the solution's coefficients at its N and gamma),
 * without branch switching (max_period is then unused); "on" appears in the canonical
 * text only when it is "ihb", so that the jobs from before it keep their identity.
 *
 * model.torque: the orbit is that of the system with the torque acting at every tau (a
 * periodic orbit has no switch-on, so t_on is not used; the guess's transient, the
 * shooting, the monodromy and the orbit's samples all take the always-on torque). The
 * torque must repeat with the period q T: a constant; a periodic one with omega q / eta
 * a whole number k (omega / eta = p / q' rational needs q a multiple of q'), for method
 * ihb also k <= N (harmonic k of eta / q; the automatic N starts at or above it); a
 * square wave with frequency q T whole, for method shooting only (its harmonics do not
 * end: harmonic balance at finite N would solve another system). The continuation takes
 * the same torque on both its equations (in eta only a constant one: T moves along the
 * branch). Everything else is 422 with the reason.
 */
#include "api/desc.h"
#include "api/checkpoint.h"

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/continuation.h"
#include "core/ihb.h"
#include "core/shooting.h"

#define GB_IHBJ_AUTO_N0 64        /* first N of the automatic growth, per T of the period
				   * (64 q, at most GB_IHBJ_AUTO_N0_MAX) */
#define GB_IHBJ_AUTO_N0_MAX 256
#define GB_IHBJ_AUTO_NMAX 1024    /* its last */
#define GB_IHBJ_POINTS_MAX 20000  /* orbit samples */
#define GB_IHBJ_CONT_NMAX 512     /* harmonics of a continuation on the ihb equations */

typedef struct gb_ihbj {
	gb_model model;            /* parameters */
	gb_torque torque;          /* model.torque (GB_TORQUE_NONE: none) */
	gb_torque torque_on;       /* the same acting at every tau (t_on 0): the orbit's */
	long torque_harmonic;      /* its cycles per q T (0: constant or none) */
	long q;                    /* period q T */
	int shooting;              /* method: 0 ihb, 1 shooting */
	long harmonics;            /* N, 0: automatic */
	double truncation_tol;     /* for the automatic N */
	int winding_given;         /* winding set */
	long winding;              /* turns of beta per q T */
	double initial[3];         /* start of the guess's trajectory */
	long transient_periods;    /* before the guess is sampled */
	int guess_shooting;        /* guess: 0 trajectory, 1 shooting */
	double *coef;              /* 2 (2 coef_N + 1) given coefficients (x1, x2), or NULL */
	long coef_N;               /* their harmonics */
	double tol;                /* Newton tolerance */
	long max_points;           /* orbit samples */
	long hill_harmonics;       /* Hill matrix harmonics */
	gb_integrator integ;       /* for trajectories and the monodromy */
	int cont;                  /* "continuation" given */
	int cont_parameter;        /* its model field */
	double cont_from, cont_to; /* its bounds */
	long cont_points;          /* max_points per branch and side */
	long cont_period;          /* max_period: switching up to this period */
	double cont_step;          /* max_step: largest arclength step */
	int cont_ihb;              /* "on": 0 shooting, 1 ihb */
} gb_ihbj;

static const char *const gb_ihbj_methods[] = { "ihb", "shooting", NULL };
static const char *const gb_ihbj_guesses[] = { "trajectory", "shooting", NULL };
static const char *const gb_ihbj_cont_ons[] = { "shooting", "ihb", NULL };

static double gb_ihbj_horizon(const gb_fctx *c)
{
	const gb_ihbj *j = c->spec;

	return (double)(j->transient_periods + j->q) * c->T;
}

static const gb_integrator_rules gb_ihbj_rules = {
	.allow_error = 0, .default_error = 0, .default_method = &gb_stepper_dop853,
	.default_rtol = 1e-12, .estimate = 0, .horizon = gb_ihbj_horizon,
	.horizon_ptr = "/transient_periods",
};

/* "coefficients": {"x1": [odd count], "x2": [the same count]}, a guess for method ihb.
 * No x3: it is not an unknown (x2's derivative, from x2 and the winding), and a value
 * that would be read and dropped is refused (the result's coefficients hold an x3:
 * give x1 and x2 of it, or from_job). */
static int gb_fc_coef_parse(const json_t *root, const char *base, const gb_fdesc *f,
			    gb_fctx *c, gb_problem *p)
{
	static const char *const keys[] = { "x1", "x2", NULL };
	gb_ihbj *j = c->spec;
	const json_t *obj, *a[2];
	size_t n, i;
	int k;

	if (gb_spec_object(root, "", "coefficients", &obj, p))
		return -1;
	if (obj == NULL)
		return 0;
	if (json_object_get(obj, "x3") != NULL)
		return gb_problem_set(p, 422, "unknown-field", NULL, "/coefficients/x3",
				      "x3 is not a guess of its own (it is x2's derivative, made "
				      "from x2 and the winding): give x1 and x2 only");
	if (gb_field_check_keys(obj, "/coefficients", keys, p))
		return -1;
	for (k = 0; k < 2; k++) {
		a[k] = json_object_get(obj, k ? "x2" : "x1");
		if (!json_is_array(a[k]))
			return gb_problem_set(p, 422, "invalid-type", NULL,
					      k ? "/coefficients/x2" : "/coefficients/x1",
					      "an array of 2 N + 1 numbers [a0, a1, b1, ...] is needed");
	}
	n = json_array_size(a[0]);
	if (n % 2 == 0 || n > 2 * GB_IHB_N_MAX + 1)
		return gb_problem_set(p, 422, "out-of-range", NULL, "/coefficients/x1",
				      "%zu coefficients: need an odd count up to %d", n,
				      2 * GB_IHB_N_MAX + 1);
	if (json_array_size(a[1]) != n)
		return gb_problem_set(p, 422, "out-of-range", NULL, "/coefficients/x2",
				      "x2 needs as many coefficients as x1 (%zu)", n);
	j->coef_N = (long)(n - 1) / 2;
	j->coef = malloc(2 * n * sizeof *j->coef);
	if (j->coef == NULL)
		return gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
	for (k = 0; k < 2; k++)
		for (i = 0; i < n; i++) {
			char ptr[64];

			snprintf(ptr, sizeof ptr, "/coefficients/x%d/%zu", k + 1, i);
			if (gb_field_number(json_array_get(a[k], i), ptr, &j->coef[k * n + i], p))
				return -1;
		}
	if (j->shooting)
		return gb_problem_set(p, 422, "invalid-combination", NULL, "/coefficients",
				      "coefficients are a guess for method ihb only");
	return 0;
}

static int gb_fc_coef_canonical(const gb_fdesc *f, const void *spec, gb_strbuf *b)
{
	const gb_ihbj *j = spec;
	long i, n = 2 * j->coef_N + 1;
	int k;

	if (j->coef == NULL)
		return 0;
	for (k = 0; k < 2; k++) {
		gb_strbuf_add(b, k ? "],\"x2\":[" : "{\"x1\":[");
		for (i = 0; i < n; i++) {
			if (i)
				gb_strbuf_add(b, ",");
			gb_strbuf_add_double(b, j->coef[k * n + i]);
		}
	}
	gb_strbuf_add(b, "]}");
	return 1;
}

static json_t *gb_fc_coef_schema(const gb_fdesc *f)
{
	json_t *arr = json_pack("{s:s,s:i,s:i,s:{s:s},s:s}", "type", "array", "minItems", 1,
				"maxItems", 2 * GB_IHB_N_MAX + 1, "items", "type", "number",
				"description", "[a0, a1, b1, ..., aN, bN]: 2 N + 1 numbers");

	return json_pack("{s:s,s:b,s:[s,s],s:{s:O,s:o},s:{s:b}}", "type", "object",
			 "additionalProperties", 0, "required", "x1", "x2", "properties", "x1",
			 arr, "x2", arr, "x-gimbal-form", "hidden", 1);
}

static const gb_fcustom gb_fc_coef = { gb_fc_coef_parse, gb_fc_coef_canonical,
				       gb_fc_coef_schema };

/* "from_job": resolved by api/job.c into coefficients, q and winding before the rows
 * are read; here for the schema only. */
static int gb_fc_from_job_parse(const json_t *root, const char *base, const gb_fdesc *f,
				gb_fctx *c, gb_problem *p)
{
	return 0;
}

static int gb_fc_from_job_canonical(const gb_fdesc *f, const void *spec, gb_strbuf *b)
{
	return 0;
}

static json_t *gb_fc_from_job_schema(const gb_fdesc *f)
{
	return json_pack("{s:s,s:s}", "type", "string", "pattern", "^[0-9a-f]{64}$");
}

static const gb_fcustom gb_fc_from_job = { gb_fc_from_job_parse, gb_fc_from_job_canonical,
					   gb_fc_from_job_schema };

/* The rules that tie continuation to the rest of the spec. */
static int gb_ihbj_check_cont(gb_fctx *c, const gb_fdesc *f, const char *ptr, gb_problem *p)
{
	gb_ihbj *j = c->spec;
	double p0;

	if (!j->cont)
		return 0;
	if (j->cont_ihb && j->shooting)
		return gb_problem_set(p, 422, "invalid-combination", NULL, "/continuation/on",
				      "continuation on the ihb equations needs method ihb");
	if (j->cont_ihb && strcmp(gb_model_field_names[j->cont_parameter], "gamma") != 0)
		return gb_problem_set(p, 422, "out-of-range", NULL, "/continuation/parameter",
				      "continuation on the ihb equations is in gamma only");
	if (!(j->cont_from < j->cont_to))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/continuation/to",
				      "to = %.17g must be above from = %.17g", j->cont_to,
				      j->cont_from);
	p0 = *gb_model_field(&j->model, j->cont_parameter);
	if (!(p0 >= j->cont_from && p0 <= j->cont_to))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/continuation/from",
				      "the start, the model's %s = %.17g, must lie in [from, to]",
				      gb_model_field_names[j->cont_parameter], p0);
	if (j->q > GB_CONT_Q_MAX)
		return gb_problem_set(p, 422, "out-of-range", NULL, "/q",
				      "continuation is for q up to %d", GB_CONT_Q_MAX);
	return 0;
}

#define IHB(m) offsetof(gb_ihbj, m)

static const gb_fdesc gb_ihbj_cont_rows[] = {
	{ .name = "parameter", .type = GB_F_ENUM, .off = IHB(cont_parameter),
	  .names = gb_model_field_names, .nnames = GB_MODEL_NFIELDS, .dflt = 8,
	  .doc = "The model field continued in." },
	{ .name = "from", .type = GB_F_NUMBER, .off = IHB(cont_from), .flags = GB_FD_REQUIRED,
	  .doc = "Lower end; the model's value of the parameter lies in [from, to]." },
	{ .name = "to", .type = GB_F_NUMBER, .off = IHB(cont_to), .flags = GB_FD_REQUIRED,
	  .doc = "Upper end, > from." },
	{ .name = "max_points", .type = GB_F_INTEGER, .off = IHB(cont_points),
	  .flags = GB_FD_MIN | GB_FD_MAX, .lo = 2, .hi = GB_CONT_POINTS_MAX, .dflt = 200,
	  .doc = "Most points per branch and side." },
	{ .name = "max_period", .type = GB_F_INTEGER, .off = IHB(cont_period),
	  .flags = GB_FD_MIN | GB_FD_MAX, .lo = 1, .hi = GB_CONT_Q_MAX, .dflt = 4,
	  .doc = "Branches are switched onto at period doublings up to this period (in T)." },
	{ .name = "max_step", .type = GB_F_NUMBER, .off = IHB(cont_step),
	  .flags = GB_FD_MIN | GB_FD_MAX | GB_FD_OMIT_DEFAULT, .lo = 1e-6, .hi = 1,
	  .dflt = GB_CONT_DS_MAX_DEFAULT, .doc = "Largest arclength step in (state, "
	  "parameter) space: smaller resolves a branch more finely (max_points bounds it)." },
	{ .name = "on", .type = GB_F_ENUM, .off = IHB(cont_ihb), .names = gb_ihbj_cont_ons,
	  .flags = GB_FD_OMIT_DEFAULT, .dflt = 0, .doc = "The equations continued: "
	  "shooting (robust through folds, switches branches) or ihb (method ihb, gamma "
	  "only, no branch switching)." },
	{ .name = NULL }
};

static const double gb_ihbj_initial[3] = { 1.0, 3.0, 0.0 };
static const gb_model_arg gb_ihbj_model_arg = { IHB(torque) };

const gb_fdesc gb_ihb_rows[] = {
	{ .name = "kind", .type = GB_F_KIND },
	{ .name = "model", .type = GB_F_CUSTOM, .off = IHB(model), .custom = &gb_fc_model,
	  .arg = &gb_ihbj_model_arg, .doc = "The parameters. A torque acts at every tau "
	  "(t_on not used) and must repeat with q T: a constant, or omega q / eta whole (and "
	  "<= harmonics for method ihb); a square wave for method shooting only." },
	{ .name = "q", .type = GB_F_INTEGER, .off = IHB(q), .flags = GB_FD_MIN | GB_FD_MAX,
	  .lo = 1, .hi = GB_SHOOTING_Q_MAX, .dflt = 1, .doc = "Subharmonic order: the period "
	  "is q T.", .form = "{\"group\":\"Periodic solution\",\"label\":\"q (period q T)\"}" },
	{ .name = "method", .type = GB_F_ENUM, .off = IHB(shooting), .names = gb_ihbj_methods,
	  .dflt = 0, .doc = "ihb: incremental harmonic balance (AFT, Galerkin, dense LU); "
	  "shooting: Newton on the q-th stroboscopic iterate.",
	  .form = "{\"group\":\"Periodic solution\"}" },
	{ .name = "harmonics", .type = GB_F_INTEGER, .off = IHB(harmonics),
	  .flags = GB_FD_OPTIONAL | GB_FD_MIN | GB_FD_MAX, .lo = 1, .hi = GB_IHB_N_MAX,
	  .doc = "N, harmonics of eta / q kept; omitted: from 64 q (at most 256) to 1024, "
	  "each next N predicted from the decay of the harmonics, until the tail estimate "
	  "is at most truncation_tol (a failed N or a shorter orbit restarts from the guess "
	  "at a larger N); a solution that is a shorter orbit traversed several times is "
	  "refused.",
	  .form = "{\"group\":\"Periodic solution\",\"label\":\"harmonics N\","
	  "\"placeholder\":\"automatic\"}" },
	{ .name = "guess", .type = GB_F_ENUM, .off = IHB(guess_shooting),
	  .names = gb_ihbj_guesses, .dflt = 0, .doc = "trajectory: the orbit after "
	  "transient_periods from initial, Fourier transformed; shooting: Newton on the "
	  "stroboscopic map from there first (the way to an unstable orbit).",
	  .form = "{\"group\":\"Guess\"}" },
	{ .name = "transient_periods", .type = GB_F_INTEGER, .off = IHB(transient_periods),
	  .flags = GB_FD_MIN | GB_FD_MAX, .lo = 0, .hi = 100000, .dflt = 300,
	  .doc = "Periods integrated before the guess is sampled.",
	  .form = "{\"group\":\"Guess\"}" },
	{ .name = "max_points", .type = GB_F_INTEGER, .off = IHB(max_points),
	  .flags = GB_FD_MIN | GB_FD_MAX, .lo = 2, .hi = GB_IHBJ_POINTS_MAX, .dflt = 512,
	  .doc = "Samples of the orbit over q T in the result.",
	  .form = "{\"group\":\"Periodic solution\"}" },
	{ .name = "hill_harmonics", .type = GB_F_INTEGER, .off = IHB(hill_harmonics),
	  .flags = GB_FD_MIN | GB_FD_MAX, .lo = 1, .hi = GB_IHB_HILL_N_MAX,
	  .dflt = GB_IHB_HILL_N_DEFAULT, .doc = "Harmonics of Hill's matrix (stability).",
	  .form = "{\"group\":\"Periodic solution\"}" },
	{ .name = "truncation_tol", .type = GB_F_NUMBER, .off = IHB(truncation_tol),
	  .flags = GB_FD_MIN | GB_FD_MIN_OPEN | GB_FD_MAX, .lo = 0, .hi = 1, .dflt = 1e-6,
	  .doc = "The truncation error wanted of the automatic N.",
	  .form = "{\"group\":\"Periodic solution\"}" },
	{ .name = "tol", .type = GB_F_NUMBER, .off = IHB(tol), .flags = GB_FD_MIN | GB_FD_MAX,
	  .lo = 1e-14, .hi = 1e-2, .dflt = 1e-10, .doc = "Newton tolerance.",
	  .form = "{\"group\":\"Periodic solution\"}" },
	{ .name = "winding", .type = GB_F_INTEGER, .off = IHB(winding),
	  .flags = GB_FD_OPTIONAL | GB_FD_MIN | GB_FD_MAX, .lo = -1000, .hi = 1000,
	  .given_off = IHB(winding_given), .doc = "Turns of beta per q T; omitted: inferred "
	  "from the guess.", .form = "{\"group\":\"Periodic solution\","
	  "\"placeholder\":\"from the guess\"}" },
	{ .name = "initial", .type = GB_F_STATE, .off = IHB(initial),
	  .dflt_state = gb_ihbj_initial, .doc = "Start of the guess's trajectory.",
	  .form = "{\"group\":\"Guess\"}" },
	{ .name = "coefficients", .type = GB_F_CUSTOM, .custom = &gb_fc_coef,
	  .doc = "A guess by its Fourier coefficients (x2's periodic part; x3 is x2's "
	  "derivative), for method ihb." },
	{ .name = "from_job", .type = GB_F_CUSTOM, .custom = &gb_fc_from_job,
	  .flags = GB_FD_NO_CANON, .doc = "An earlier ihb job's id: its coefficients (and its "
	  "q and winding, unless given) become the guess; the canonical spec holds the "
	  "coefficients. Not with coefficients.", .form = "{\"group\":\"Guess\","
	  "\"more\":true,\"hint\":\"id of an earlier ihb job\"}" },
	{ .name = "continuation", .type = GB_F_OBJECT, .sub = gb_ihbj_cont_rows,
	  .given_off = IHB(cont), .check = gb_ihbj_check_cont, .doc = "The solution's branch "
	  "in a parameter by pseudo-arclength continuation, with its folds and period "
	  "doublings, switching branches at each period doubling up to max_period.",
	  .form = "{\"label\":\"Continuation\",\"toggle\":true}" },
	{ .name = "integrator", .type = GB_F_CUSTOM, .off = IHB(integ),
	  .custom = &gb_fc_integrator, .arg = &gb_ihbj_rules, .doc = "For the trajectories "
	  "and the monodromy matrix. Default dop853, rtol 1e-12, atol rtol / 100.",
	  .form = "{\"label\":\"Integrator\"}" },
	{ .name = NULL }
};

/* The first N of the automatic growth: 64 q, at most 256, at least the torque's
 * harmonic. */
static int gb_ihbj_auto_N0(const gb_ihbj *j)
{
	long n = GB_IHBJ_AUTO_N0 * j->q;

	if (n > GB_IHBJ_AUTO_N0_MAX)
		n = GB_IHBJ_AUTO_N0_MAX;
	if (n < j->torque_harmonic)
		n = j->torque_harmonic;
	return (int)n;
}

/* model.torque against the period and the method (see the file comment). */
static int gb_ihbj_check_torque(gb_ihbj *j, gb_problem *p)
{
	gb_error err = { 0 };
	char ptr[sizeof err.field + 8];
	gb_status rc;

	j->torque_on = j->torque;
	j->torque_on.t_on = 0;
	j->torque_harmonic = 0;
	if (j->torque.kind == GB_TORQUE_NONE)
		return 0;
	/* at least: the transient, then one q T per orbit of the branch (Newton takes
	 * several); the orbit's torque acts from tau = 0 */
	if (gb_torque_check_work(&j->torque_on, (double)(j->transient_periods + j->q) *
				 gb_model_period(&j->model),
				 j->cont ? 2.0 * (double)j->cont_points + 1 : 1.0,
				 "the transient and one period of each orbit", p))
		return -1;
	if (j->cont && j->torque.kind != GB_TORQUE_CONSTANT &&
	    strcmp(gb_model_field_names[j->cont_parameter], "eta") == 0)
		return gb_problem_set(p, 422, "invalid-combination", NULL,
				      "/continuation/parameter", "a time-varying torque fits the "
				      "period only at the start's eta: continuing in eta would move "
				      "T under it");
	if (j->shooting)
		rc = gb_shooting_torque_fits(&j->torque_on, (double)j->q *
					     gb_model_period(&j->model), 0,
					     &j->torque_harmonic, &err);
	else
		rc = gb_ihb_torque_check(&j->model, &j->torque, (int)j->q,
					 j->harmonics ? (int)j->harmonics : GB_IHBJ_AUTO_NMAX,
					 &j->torque_harmonic, &err);
	if (rc == GB_OK)
		return 0;
	if (strcmp(err.field, "harmonics") == 0)
		snprintf(ptr, sizeof ptr, "/harmonics");
	else
		snprintf(ptr, sizeof ptr, "/model/%s",
			 strncmp(err.field, "torque", 6) == 0 ? err.field : "torque");
	return gb_problem_set(p, 422, strcmp(err.field, "harmonics") == 0 ? "out-of-range"
			      : "invalid-combination", NULL, ptr, "%s", err.msg);
}

static int gb_ihbj_parse(const json_t *root, void *spec, gb_problem *p)
{
	gb_fctx c = { .root = root, .spec = spec };

	if (gb_desc_parse(gb_ihb_rows, root, "", &c, p))
		return -1;
	return gb_ihbj_check_torque(spec, p);
}

static void gb_ihbj_clear(void *spec)
{
	free(((gb_ihbj *)spec)->coef);
}

/* What the task found (either method). */
typedef struct gb_ihbj_out {
	gb_ihb_result ihb;         /* method ihb */
	gb_shooting_result sh;     /* method shooting, or the shooting guess */
	double *orbit;             /* 3 max_points samples over q T */
	gb_cont_result cont;       /* the branches (with continuation) */
	int trials;                /* values of N tried (automatic) */
	int shooting_tries;        /* Newton runs of the shooting (method or guess) */
	double pcheck[GB_CONT_BIF_MAX];  /* on "ihb": each bifurcation's parameter located
					  * again on the shooting equations (NAN: not found) */
	int guess_fallback;        /* 1: the shooting guess found only shorter orbits, the
				    * trajectory guess was used */
	unsigned long nfe;         /* RHS evaluations of every trajectory */
	double wall_s;             /* all of the task */
} gb_ihbj_out;

static void gb_ihbj_out_free(void *out)
{
	gb_ihbj_out *o = out;

	if (o == NULL)
		return;
	gb_ihb_result_clear(&o->ihb);
	gb_shooting_result_clear(&o->sh);
	gb_cont_result_clear(&o->cont);
	free(o->orbit);
	free(o);
}

/* Shooting from the state after the transient (progress: the transient its first
 * tenth, Newton the rest). */
static gb_status gb_ihbj_shoot(const gb_ihbj *j, gb_progress_fn progress, void *ctx,
			       gb_ihbj_out *o, gb_error *err)
{
	gb_progress_span sp = { progress, ctx, 0, 0.1 };
	gb_shooting_spec s;
	gb_status rc = GB_OK;
	int period;

	memset(&s, 0, sizeof s);
	s.model = j->model;
	s.q = (int)j->q;
	memcpy(s.guess, j->initial, sizeof s.guess);
	if (j->transient_periods > 0) {
		double ends[6];

		rc = gb_shooting_orbit_torque(&j->model, &j->torque_on, j->integ.method,
					      &j->integ.ode, j->initial,
					      (int)j->transient_periods, 2, ends,
					      gb_progress_span_of(&sp), &sp, err);
		memcpy(s.guess, ends + 3, sizeof s.guess);
	}
	if (rc != GB_OK)
		return rc;
	s.winding_given = j->winding_given;
	s.winding = j->winding;
	s.tol = j->tol;
	s.max_iter = 50;
	s.method = j->integ.method;
	s.ode = j->integ.ode;
	s.torque = j->torque_on;
	/* An orbit of minimal period q T, or GB_ENOCONV (Newton found only shorter ones). */
	sp.lo = 0.1;
	sp.hi = 1;
	rc = gb_shooting_run_minimal(&s, gb_progress_span_of(&sp), &sp, &o->sh, &period,
				     &o->shooting_tries, err);
	o->nfe += o->sh.stats.nfe;
	return rc;
}

/* The ihb method: the guess, then one N or the automatic growth. */
static gb_status gb_ihbj_ihb(const gb_ihbj *j, gb_progress_fn progress, void *ctx,
			     gb_ihbj_out *o, gb_error *err)
{
	int N = j->harmonics ? (int)j->harmonics : GB_IHBJ_AUTO_N0, gN;
	/* The trajectory guess at the automatic growth's largest N, cut to each N. */
	const int NG = j->harmonics ? N : GB_IHBJ_AUTO_NMAX;
	double *g = NULL;
	long w = j->winding;
	gb_ode_stats st = {0};
	gb_ihb_spec s;
	gb_status rc = GB_OK;
	/* Progress: the guess (shooting or trajectory) its first tenth, the solve the rest. */
	gb_progress_span sp = { progress, ctx, 0, 0.1 };

	gN = j->coef != NULL ? (int)j->coef_N : NG;
	if (j->coef != NULL) {
		g = malloc(2 * (size_t)(2 * gN + 1) * sizeof *g);
		if (g != NULL)
			memcpy(g, j->coef, 2 * (size_t)(2 * gN + 1) * sizeof *g);
	} else {
		double x0[3];
		long tp = j->transient_periods;

		memcpy(x0, j->initial, sizeof x0);
		if (j->guess_shooting) {
			rc = gb_ihbj_shoot(j, gb_progress_span_of(&sp), &sp, o, err);
			if (rc == GB_ENOCONV && o->sh.section != NULL &&
			    gb_shooting_min_period(o->sh.section, (int)j->q, GB_PERIOD_TOL) < j->q) {
				/* Only shorter orbits near the shooting guess: the trajectory's. */
				o->guess_fallback = 1;
				rc = GB_OK;
			} else if (rc != GB_OK) {
				return rc;
			} else {
				memcpy(x0, o->sh.section, sizeof x0);
				tp = 0;
			}
		}
		g = malloc(2 * (size_t)(2 * gN + 1) * sizeof *g);
		if (g != NULL)
			rc = gb_ihb_guess_trajectory_torque(&j->model, &j->torque_on, x0, tp,
							    (int)j->q, gN, j->integ.method,
							    &j->integ.ode, g, &w, &st,
							    gb_progress_span_of(&sp), &sp, err);
		o->nfe += st.nfe;
		if (j->winding_given)
			w = j->winding;
	}
	if (g == NULL)
		return gb_error_set(err, GB_ENOMEM, "", "out of memory");
	if (rc != GB_OK)
		goto out;
	memset(&s, 0, sizeof s);
	s.model = j->model;
	s.q = (int)j->q;
	s.winding = w;
	s.tol = j->tol;
	s.max_iter = 60;
	s.hill_N = (int)j->hill_harmonics;
	s.method = j->integ.method;
	s.ode = j->integ.ode;
	s.guess = g;
	s.guess_N = gN;
	s.torque = j->torque_on;
	sp.lo = 0.1;
	sp.hi = 1;
	progress = gb_progress_span_of(&sp);
	ctx = &sp;
	if (j->harmonics) {
		s.N = N;
		s.halving = 1;
		rc = gb_ihb_run(&s, progress, ctx, &o->ihb, err);
		o->trials = 1;
		o->nfe += o->ihb.stats.nfe;
		if (rc == GB_OK && o->ihb.period < j->q)
			rc = gb_error_set(err, GB_ENOCONV, "guess", "the solution at N = %d is the "
					  "%d T orbit traversed %ld times (its section points repeat "
					  "after %d T), not an orbit of period %ld T: try guess "
					  "\"shooting\" or another initial state, or omit harmonics "
					  "(the automatic N restarts from the guess)", N,
					  o->ihb.period, j->q / o->ihb.period, o->ihb.period, j->q);
	} else {
		gb_ihb_auto_spec a;

		memset(&a, 0, sizeof a);
		a.base = s;
		a.truncation_tol = j->truncation_tol;
		a.N0 = gb_ihbj_auto_N0(j);
		a.N_max = GB_IHBJ_AUTO_NMAX;
		rc = gb_ihb_run_auto(&a, progress, ctx, &o->ihb, &o->trials, err);
		o->nfe += o->ihb.stats.nfe;
	}
out:
	free(g);
	return rc;
}

/*
 * Each bifurcation of a continuation on the IHB equations located again on the shooting
 * equations (the independent check of its parameter): the shooting continuation
 * (core/continuation.h, no switching) from the branch point before it over
 * gamma +- (2 |gamma - gamma_before| + 0.002) within [from, to]; its bifurcation of the
 * same type nearest gives pcheck (NAN when there is none).
 */
static gb_status gb_ihbj_cont_check(const gb_ihbj *j, gb_progress_fn progress, void *ctx,
				    gb_ihbj_out *o, gb_error *err)
{
	const gb_cont_result *cr = &o->cont;
	int k, i;

	for (k = 0; k < cr->nbif; k++) {
		const gb_cont_bif *f = &cr->bif[k];
		const gb_cont_point *b = &cr->br[f->branch].pt[f->between];
		double g = f->at.p, d = 2 * fabs(g - b->p) + 0.002, best = NAN;
		gb_cont_spec s;
		gb_cont_result r;
		gb_error e = {0};
		gb_status crc;

		memset(&s, 0, sizeof s);
		s.model = j->model;
		s.model.gamma = b->p;
		s.parameter = j->cont_parameter;
		s.from = fmax(j->cont_from, fmin(g, b->p) - d);
		s.to = fmin(j->cont_to, fmax(g, b->p) + d);
		s.q = (int)j->q;
		s.winding = o->ihb.winding;
		memcpy(s.x0, b->x, sizeof s.x0);
		s.max_points = 60;
		s.max_q = (int)j->q;
		s.tol = j->tol;
		s.method = j->integ.method;
		s.ode = j->integ.ode;
		s.torque = j->torque_on;
		crc = s.from < s.to ? gb_cont_run(&s, progress, ctx, &r, &e) : GB_EINVAL;
		if (crc == GB_ECANCELED) {
			gb_cont_result_clear(&r);
			return gb_error_set(err, GB_ECANCELED, "", "cancelled");
		}
		if (crc == GB_OK)
			for (i = 0; i < r.nbif; i++)
				if (r.bif[i].type == f->type && r.bif[i].located &&
				    (isnan(best) || fabs(r.bif[i].at.p - g) < fabs(best - g)))
					best = r.bif[i].at.p;
		if (s.from < s.to) {
			o->nfe += r.stats.nfe;
			gb_cont_result_clear(&r);
		}
		o->pcheck[k] = best;
	}
	return GB_OK;
}

/* The branches from the solution's section point. rp, rctx: the task's report pair (its
 * sink's checkpoints: the continuation on the shooting equations keeps them). */
/*
 * The stage of a continuation with the continued parameter's value at each step (the
 * core's save hook, called at every step along a branch with the points so far), ahead
 * of the checkpoint's own hook when one is kept (save, save_ctx: NULL when none). It
 * only reads the snapshot: the run is the same with or without it.
 */
typedef struct gb_ihbj_watch {
	gb_progress_fn rp;          /* the task's report pair (its sink) */
	void *rctx;
	const char *param;          /* the continued parameter's name */
	void (*cont_save)(const gb_cont_snap *snap, void *ctx);
	void (*ihbc_save)(const gb_ihb_cont_snap *snap, void *ctx);
	void *save_ctx;
} gb_ihbj_watch;

static void gb_ihbj_watch_cont(const gb_cont_snap *sn, void *ctx)
{
	const gb_ihbj_watch *w = ctx;

	if (sn->n >= 1)
		gb_report_stage(w->rp, w->rctx, "continuation", w->param, sn->buf[sn->n - 1].p);
	if (w->cont_save != NULL)
		w->cont_save(sn, w->save_ctx);
}

static void gb_ihbj_watch_ihbc(const gb_ihb_cont_snap *sn, void *ctx)
{
	const gb_ihbj_watch *w = ctx;

	if (sn->np >= 1)
		gb_report_stage(w->rp, w->rctx, "continuation", w->param, sn->pts[sn->np - 1].p);
	if (w->ihbc_save != NULL)
		w->ihbc_save(sn, w->save_ctx);
}

static gb_status gb_ihbj_cont(const gb_ihbj *j, gb_progress_fn progress, void *ctx,
			      gb_progress_fn rp, void *rctx, gb_ihbj_out *o, gb_error *err)
{
	gb_ihbj_watch w = { rp, rctx, gb_model_field_names[j->cont_parameter], NULL, NULL,
			    NULL };
	gb_ckpt_cont ck;
	gb_cont_spec s;
	gb_status rc;

	if (j->cont_ihb) {
		gb_ihb_cont_spec h;
		gb_ckpt_ihbc hk;

		/* Each point costs ~ 4 dense LUs of 2 (2 N + 1) + 1: 0.5 s at N = 256. */
		if (o->ihb.N > GB_IHBJ_CONT_NMAX)
			return gb_error_set(err, GB_EINVAL, "harmonics", "continuation on the ihb "
					    "equations is for N up to %d (the solution has N = %d: "
					    "give harmonics)", GB_IHBJ_CONT_NMAX, o->ihb.N);
		memset(&h, 0, sizeof h);
		h.model = j->model;
		h.from = j->cont_from;
		h.to = j->cont_to;
		h.q = (int)j->q;
		h.N = o->ihb.N;
		h.winding = o->ihb.winding;
		h.start = o->ihb.coef;      /* its first 2 (2 N + 1): u1, u2 */
		h.max_points = (int)j->cont_points;
		h.ds_max = j->cont_step;
		h.tol = j->tol;
		h.method = j->integ.method;
		h.ode = j->integ.ode;
		h.torque = j->torque_on;
		gb_ckpt_ihbc_init(&hk, &h, rp, rctx);
		w.ihbc_save = h.save;       /* the checkpoints' hook, if any, after the stage */
		w.save_ctx = h.save_ctx;
		h.save = gb_ihbj_watch_ihbc;
		h.save_ctx = &w;
		rc = gb_ihb_cont_run(&h, progress, ctx, &o->cont, err);
		gb_ckpt_ihbc_resumed(&hk, err, rc);
		if (rc == GB_EINVAL && h.resume != NULL && strcmp(err->field, "resume") == 0) {
			/* a state that does not fit: from the start */
			gb_cont_result_clear(&o->cont);
			memset(err, 0, sizeof *err);
			h.resume = NULL;
			rc = gb_ihb_cont_run(&h, progress, ctx, &o->cont, err);
		}
		gb_ckpt_ihbc_clear(&hk);
		o->nfe += o->cont.stats.nfe;
		o->wall_s += o->cont.wall_s;
		if (rc == GB_OK)
			rc = gb_ihbj_cont_check(j, progress, ctx, o, err);
		return rc;
	}
	memset(&s, 0, sizeof s);
	s.model = j->model;
	s.parameter = j->cont_parameter;
	s.from = j->cont_from;
	s.to = j->cont_to;
	s.q = (int)j->q;
	s.winding = j->shooting ? o->sh.winding : o->ihb.winding;
	memcpy(s.x0, j->shooting ? o->sh.section : o->ihb.section, sizeof s.x0);
	s.max_points = (int)j->cont_points;
	s.max_q = (int)j->cont_period;
	s.ds_max = j->cont_step;
	s.tol = j->tol;
	s.method = j->integ.method;
	s.ode = j->integ.ode;
	s.torque = j->torque_on;
	gb_ckpt_cont_init(&ck, &s, rp, rctx);
	w.cont_save = s.save;               /* the checkpoints' hook, if any, after the stage */
	w.save_ctx = s.save_ctx;
	s.save = gb_ihbj_watch_cont;
	s.save_ctx = &w;
	rc = gb_cont_run(&s, progress, ctx, &o->cont, err);
	gb_ckpt_cont_resumed(&ck, err, rc);
	if (rc == GB_EINVAL && s.resume != NULL && strcmp(err->field, "resume") == 0) {
		/* a state that does not fit: from the start */
		gb_cont_result_clear(&o->cont);
		memset(err, 0, sizeof *err);
		s.resume = NULL;
		rc = gb_cont_run(&s, progress, ctx, &o->cont, err);
	}
	gb_ckpt_cont_clear(&ck);
	o->nfe += o->cont.stats.nfe;
	o->wall_s += o->cont.wall_s;
	return rc;
}

static gb_status gb_ihbj_task(const void *spec, size_t i, gb_progress_fn progress, void *ctx,
			      void **out, gb_problem *p)
{
	const gb_ihbj *j = spec;
	gb_ihbj_out *o = calloc(1, sizeof *o);
	gb_error err = {0};
	gb_status rc;
	long k;
	/* With continuation the solution and its orbit report into the first tenth and the
	 * continuation (most of the work: 4.4 s of 4.4 s for Fig. 11's) into the rest, so the
	 * job's progress does not reach 1 before the branches are started. */
	gb_progress_span sp = { progress, ctx, 0, j->cont ? 0.1 : 1 }, cp = { progress, ctx, 0.1, 1 };
	gb_progress_fn cont_progress = progress, rp = progress;   /* rp, rctx: the stages' */
	void *cont_ctx = ctx, *rctx = ctx;

	(void)i;
	*out = NULL;
	if (o == NULL) {
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		return GB_ENOMEM;
	}
	if (j->cont) {
		cont_progress = gb_progress_span_of(&cp);
		cont_ctx = &cp;
		progress = gb_progress_span_of(&sp);
		ctx = &sp;
	}
	gb_report_stage(rp, rctx, j->shooting ? "shooting" : "harmonic balance and hill", NULL, 0);
	rc = j->shooting ? gb_ihbj_shoot(j, progress, ctx, o, &err)
			 : gb_ihbj_ihb(j, progress, ctx, o, &err);
	if (rc == GB_OK)
		gb_report_stage(rp, rctx, "orbit", NULL, 0);
	if (rc == GB_OK) {
		o->orbit = malloc(3 * (size_t)j->max_points * sizeof *o->orbit);
		if (o->orbit == NULL)
			rc = gb_error_set(&err, GB_ENOMEM, "", "out of memory");
	}
	if (rc == GB_OK && j->shooting) {
		rc = gb_shooting_orbit_torque(&j->model, &j->torque_on, j->integ.method,
					      &j->integ.ode, o->sh.section, (int)j->q,
					      (int)j->max_points, o->orbit, progress, ctx, &err);
		o->wall_s = o->sh.wall_s;
	} else if (rc == GB_OK) {
		double h = (double)j->q * gb_model_period(&j->model) / (double)(j->max_points - 1);

		/* max_points N terms: 0.2 s at 20000 and N = 2048, so checked every 256. */
		for (k = 0; rc == GB_OK && k < j->max_points; k++) {
			if (progress != NULL && k % 256 == 0 && progress(1.0, ctx) != 0)
				rc = gb_error_set(&err, GB_ECANCELED, "", "cancelled");
			else
				gb_ihb_eval(&o->ihb, (double)k * h, o->orbit + 3 * k);
		}
		o->wall_s = o->ihb.wall_s + o->sh.wall_s;
	}
	if (rc == GB_OK && j->cont) {
		gb_report_stage(rp, rctx, "continuation", NULL, 0);
		rc = gb_ihbj_cont(j, cont_progress, cont_ctx, rp, rctx, o, &err);
	}
	if (rc == GB_ENOCONV) {
		/* A refusal: what was found is not the solution asked for (err says why and
		 * what to change; its field names the member to change). */
		char ptr[sizeof err.field + 1] = "";

		if (err.field[0] != '\0')
			snprintf(ptr, sizeof ptr, "/%s", err.field);
		gb_ihbj_out_free(o);
		gb_problem_set(p, 422, "job-failed", NULL, ptr, "%s", err.msg);
		return rc;
	}
	if (rc != GB_OK) {
		gb_ihbj_out_free(o);
		return gb_core_failed(rc, &err, p);
	}
	*out = o;
	return GB_OK;
}

static double gb_ihbj_wrap(double b)
{
	double w = remainder(b, 2 * M_PI);

	return w == -M_PI ? M_PI : w;
}

/* An array of the three [re, im] multipliers into *out (base its pointer). */
static gb_status gb_ihbj_mult_arr(const double m[3][2], const char *base, json_t **out,
				  gb_problem *p)
{
	json_t *a = json_array();
	gb_status rc = GB_OK;
	int k;

	*out = NULL;
	for (k = 0; a != NULL && rc == GB_OK && k < 3; k++) {
		json_t *e = NULL;

		rc = gb_enc_reals(m[k], 2, base, &e, p);
		if (rc == GB_OK && json_array_append_new(a, e) != 0)
			rc = GB_ENOMEM;
	}
	if (a == NULL || rc == GB_ENOMEM) {
		json_decref(a);
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		return GB_ENOMEM;
	}
	if (rc != GB_OK) {
		json_decref(a);
		return rc;
	}
	*out = a;
	return GB_OK;
}

static gb_status gb_ihbj_mult(json_t *doc, const char *key, const double m[3][2],
			      gb_problem *p)
{
	json_t *a = NULL;
	char base[48];
	gb_status rc;

	snprintf(base, sizeof base, "/%s", key);
	rc = gb_ihbj_mult_arr(m, base, &a, p);
	return rc == GB_OK ? gb_enc_set_new(doc, "", key, a, p) : rc;
}

/* A value that may be infinite or absent (< 0) as null. */
static gb_status gb_ihbj_opt_real(json_t *obj, const char *base, const char *key, double v,
				  gb_problem *p)
{
	if (!isfinite(v) || v < 0)
		return gb_enc_set_new(obj, base, key, json_null(), p);
	return gb_enc_set_real(obj, base, key, v, p);
}

static gb_status gb_ihbj_enc_coef(json_t *doc, const gb_ihb_result *r, gb_problem *p)
{
	json_t *c = json_object(), *a = NULL;
	size_t L = 2 * (size_t)r->N + 1;
	gb_status rc = gb_enc_set_new(doc, "", "coefficients", c, p);
	int k;

	for (k = 0; rc == GB_OK && k < 3; k++) {
		char key[4], base[32];

		snprintf(key, sizeof key, "x%d", k + 1);
		snprintf(base, sizeof base, "/coefficients/%s", key);
		rc = gb_enc_reals(r->coef + k * L, L, base, &a, p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(c, "/coefficients", key, a, p);
	}
	return rc;
}

/* The q section states of a point, beta wrapped, as rows at base. */
static gb_status gb_ihbj_enc_sec(const double *x, int q, const char *base, json_t **out,
				 gb_problem *p)
{
	double w[3 * GB_CONT_Q_MAX];
	int k;

	for (k = 0; k < 3 * q; k++)
		w[k] = k % 3 == 1 ? gb_ihbj_wrap(x[k]) : x[k];
	return gb_enc_rows3(w, (size_t)q, base, out, p);
}

/* obj[key] = array of n values v. */
static gb_status gb_ihbj_set_reals(json_t *obj, const char *base, const char *key,
				   const double *v, size_t n, gb_problem *p)
{
	char ptr[96];
	json_t *a = NULL;
	gb_status rc;

	gb_pointer_join(ptr, sizeof ptr, base, key);
	rc = gb_enc_reals(v, n, ptr, &a, p);
	return rc == GB_OK ? gb_enc_set_new(obj, base, key, a, p) : rc;
}

/* Branch bi as an object into *out (base its pointer). */
static gb_status gb_ihbj_enc_branch(const gb_cont_result *cr, int bi, const char *base,
				    json_t **out, gb_problem *p)
{
	const gb_cont_branch *br = &cr->br[bi];
	json_t *o = json_object(), *sec = json_array(), *mu = json_array(), *st = json_array(),
	       *ends = json_array();
	double *v = malloc(3 * (size_t)br->n * sizeof *v);
	gb_status rc = GB_OK;
	char ptr[96];
	int k, i;

	*out = o;
	if (o == NULL || sec == NULL || mu == NULL || st == NULL || ends == NULL || v == NULL) {
		json_decref(sec);
		json_decref(mu);
		json_decref(st);
		json_decref(ends);
		free(v);
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		return GB_ENOMEM;
	}
	for (k = 0; k < 2; k++)
		json_array_append_new(ends, json_string(gb_cont_end_name(br->end[k])));
	rc = gb_enc_set_new(o, base, "q", json_integer(br->q), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, base, "winding", json_integer(br->winding), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, base, "from_bifurcation",
				    br->parent < 0 ? json_null() : json_integer(br->parent), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, base, "points", json_integer(br->n), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, base, "ends", ends, p);
	else
		json_decref(ends);
	for (k = 0; k < br->n; k++) {
		v[k] = br->pt[k].p;
		v[br->n + k] = br->pt[k].s;
		v[2 * br->n + k] = hypot(br->pt[k].mult[0][0], br->pt[k].mult[0][1]);
	}
	if (rc == GB_OK)
		rc = gb_ihbj_set_reals(o, base, "parameter", v, (size_t)br->n, p);
	if (rc == GB_OK)
		rc = gb_ihbj_set_reals(o, base, "arclength", v + br->n, (size_t)br->n, p);
	if (rc == GB_OK)
		rc = gb_ihbj_set_reals(o, base, "max_multiplier", v + 2 * br->n, (size_t)br->n, p);
	for (k = 0; rc == GB_OK && k < br->n; k++) {
		json_t *a = NULL, *m = NULL;

		snprintf(ptr, sizeof ptr, "%s/section/%d", base, k);
		rc = gb_ihbj_enc_sec(br->pt[k].x, br->q, ptr, &a, p);
		if (rc == GB_OK && json_array_append_new(sec, a) != 0)
			rc = GB_ENOMEM;
		snprintf(ptr, sizeof ptr, "%s/multipliers/%d", base, k);
		if (rc == GB_OK)
			rc = gb_ihbj_mult_arr((const double (*)[2])br->pt[k].mult, ptr, &m, p);
		if (rc == GB_OK && json_array_append_new(mu, m) != 0)
			rc = GB_ENOMEM;
		if (rc == GB_OK && json_array_append_new(st, json_boolean(br->pt[k].stable)) != 0)
			rc = GB_ENOMEM;
	}
	free(v);
	if (rc == GB_ENOMEM && p->status == 0)
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
	i = rc == GB_OK;
	if (i)
		rc = gb_enc_set_new(o, base, "section", sec, p);
	else
		json_decref(sec);
	if (i && rc == GB_OK)
		rc = gb_enc_set_new(o, base, "stable", st, p);
	else
		json_decref(st);
	if (i && rc == GB_OK)
		rc = gb_enc_set_new(o, base, "multipliers", mu, p);
	else
		json_decref(mu);
	return rc;
}

/* One bifurcation as an object into *out. */
static gb_status gb_ihbj_enc_bif(const gb_cont_result *cr, const double *pcheck, int fi,
				 const char *base, json_t **out, gb_problem *p)
{
	const gb_cont_bif *f = &cr->bif[fi];
	const gb_cont_branch *br = &cr->br[f->branch];
	json_t *o = json_object(), *a = NULL;
	char ptr[96];
	gb_status rc;

	*out = o;
	rc = gb_enc_set_new(o, base, "type", json_string(gb_cont_bif_name(f->type)), p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(o, base, "parameter", f->at.p, p);
	gb_pointer_join(ptr, sizeof ptr, base, "multiplier");
	if (rc == GB_OK)
		rc = gb_enc_reals(f->mult, 2, ptr, &a, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, base, "multiplier", a, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, base, "branch", json_integer(f->branch), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, base, "q", json_integer(br->q), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, base, "winding", json_integer(br->winding), p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(o, base, "arclength", f->at.s, p);
	gb_pointer_join(ptr, sizeof ptr, base, "section");
	if (rc == GB_OK)
		rc = gb_ihbj_enc_sec(f->at.x, br->q, ptr, &a, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, base, "section", a, p);
	gb_pointer_join(ptr, sizeof ptr, base, "multipliers");
	if (rc == GB_OK)
		rc = gb_ihbj_mult_arr(f->at.mult, ptr, &a, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, base, "multipliers", a, p);
	if (rc == GB_OK)
		rc = gb_ihbj_set_reals(o, base, "eigenvector", f->vec, 3, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, base, "switched_to",
				    f->child < 0 ? json_null() : json_integer(f->child), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, base, "location_steps", json_integer(f->iterations), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, base, "located", json_boolean(f->located), p);
	if (rc == GB_OK && pcheck != NULL) {
		double c = pcheck[fi];

		rc = gb_ihbj_opt_real(o, base, "parameter_shooting", isnan(c) ? -1 : c, p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(o, base, "parameter_error", isnan(c) ? json_null() :
					    json_real(fabs(c - f->at.p)), p);
	}
	return rc;
}

/* branch, branches, bifurcations and the continuation's accuracy and cost. */
static gb_status gb_ihbj_enc_cont(const gb_ihbj *j, const gb_cont_result *cr,
				  const double *pcheck, json_t *doc, json_t *acc, json_t *cost,
				  gb_problem *p)
{
	json_t *brs = json_array(), *bifs = json_array(), *o = NULL;
	gb_status rc;
	char ptr[64];
	int k;

	rc = gb_ihbj_enc_branch(cr, 0, "/branch", &o, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "branch", o, p);
	else
		json_decref(o);
	for (k = 1; rc == GB_OK && k < cr->nbranch; k++) {
		snprintf(ptr, sizeof ptr, "/branches/%d", k - 1);
		rc = gb_ihbj_enc_branch(cr, k, ptr, &o, p);
		if (rc == GB_OK && json_array_append_new(brs, o) != 0)
			rc = GB_ENOMEM;
		else if (rc != GB_OK)
			json_decref(o);
	}
	for (k = 0; rc == GB_OK && k < cr->nbif; k++) {
		snprintf(ptr, sizeof ptr, "/bifurcations/%d", k);
		rc = gb_ihbj_enc_bif(cr, j->cont_ihb ? pcheck : NULL, k, ptr, &o, p);
		if (rc == GB_OK && json_array_append_new(bifs, o) != 0)
			rc = GB_ENOMEM;
		else if (rc != GB_OK)
			json_decref(o);
	}
	if (rc == GB_ENOMEM && p->status == 0)
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "branches", brs, p);
	else
		json_decref(brs);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "bifurcations", bifs, p);
	else
		json_decref(bifs);
	if (rc == GB_OK) {
		json_t *c = json_object();

		rc = gb_enc_set_new(acc, "/accuracy", "continuation", c, p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(c, "/accuracy/continuation", "method", json_string(
				j->cont_ihb ?
				"pseudo-arclength on the IHB equations (the harmonic coefficients at "
				"the solution's N and gamma; exact Jacobian with dR/dgamma, dense LU), "
				"corrector to tol on the max-norm of the Newton step; stability from "
				"the monodromy along each solution; no branch switching" :
				"pseudo-arclength on the shooting equations (the section state and "
				"the parameter; Phi from the variational equations, dF/dp by central "
				"differences), corrector to tol on the max-norm of the Newton step"), p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(c, "/accuracy/continuation", "parameter",
					    json_string(gb_model_field_names[j->cont_parameter]), p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(c, "/accuracy/continuation", "location_tol", 1e-10, p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(c, "/accuracy/continuation", "location_kind", json_string(
				j->cont_ihb ?
				"|mu -+ 1| of the crossing multiplier at a located fold or period "
				"doubling (Illinois secant on det(Phi -+ I) along the chord between "
				"two points)" :
				"|mu -+ 1| of the crossing multiplier at a located fold or period "
				"doubling (Illinois secant on det(Phi -+ I) along the arclength)"), p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(c, "/accuracy/continuation", "dropped",
					    json_integer(cr->dropped), p);
		if (rc == GB_OK && j->cont_ihb)
			rc = gb_enc_set_new(c, "/accuracy/continuation", "parameter_error_kind",
					    json_string(
				"each bifurcation's parameter_error: |gamma - gamma_shooting|, "
				"gamma_shooting (parameter_shooting) the same bifurcation located "
				"again by continuation on the shooting equations from the branch point "
				"before it (null when none was found there); the IHB gamma carries "
				"the truncation error of its N"), p);
	}
	if (rc == GB_OK)
		rc = gb_enc_set_real(cost, "/cost", "continuation_s", cr->wall_s, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(cost, "/cost", "continuation_flows",
				    json_integer((json_int_t)cr->maps), p);
	return rc;
}

static gb_status gb_ihbj_reduce(const void *spec, void *const *outs, size_t n, char **result,
				size_t *len, gb_problem *p)
{
	const gb_ihbj *j = spec;
	const gb_ihbj_out *o = outs[0];
	const gb_ihb_result *r = &o->ihb;
	const gb_shooting_result *s = &o->sh;
	json_t *doc = json_object(), *acc = json_object(), *cost = json_object(), *a = NULL;
	double sec[3 * GB_SHOOTING_Q_MAX];
	const double *src = j->shooting ? s->section : r->section;
	gb_status rc;
	long k;

	(void)n;
	rc = gb_enc_set_new(doc, "", "kind", json_string("ihb"), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "accuracy", acc, p);
	else
		json_decref(acc);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "cost", cost, p);
	else
		json_decref(cost);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "method", json_string(j->shooting ? "shooting" : "ihb"),
				    p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "q", json_integer(j->q), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "winding",
				    json_integer(j->shooting ? s->winding : r->winding), p);
	for (k = 0; k < 3 * j->q; k++)
		sec[k] = k % 3 == 1 ? gb_ihbj_wrap(src[k]) : src[k];
	if (rc == GB_OK)
		rc = gb_enc_rows3(sec, (size_t)j->q, "/section", &a, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "section", a, p);
	if (rc == GB_OK)
		rc = gb_enc_rows3(o->orbit, (size_t)j->max_points, "/orbit/x", &a, p);
	if (rc == GB_OK) {
		json_t *orb = json_object();

		rc = gb_enc_set_new(doc, "", "orbit", orb, p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(orb, "/orbit", "x", a, p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(orb, "/orbit", "tau_end",
					     (double)j->q * gb_model_period(&j->model), p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(orb, "/orbit", "points", json_integer(j->max_points), p);
	}
	if (rc == GB_OK)
		rc = gb_enc_set_real(doc, "", "residual", j->shooting ? s->residual : r->residual, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "iterations",
				    json_integer(j->shooting ? s->iterations : r->iterations), p);
	if (rc == GB_OK)
		rc = gb_ihbj_mult(doc, "floquet_multipliers", j->shooting ? s->mult : r->mult, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "stable",
				    json_boolean(j->shooting ? s->stable : r->stable), p);
	if (rc == GB_OK && !j->shooting) {
		rc = gb_ihbj_enc_coef(doc, r, p);
		if (rc == GB_OK)
			rc = r->hill_resolved ? gb_ihbj_mult(doc, "hill", r->hill, p)
					      : gb_enc_set_new(doc, "", "hill", json_null(), p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(doc, "", "hill_stable", r->hill_resolved
					    ? json_boolean(r->hill_stable) : json_null(), p);
		if (rc == GB_OK)
			rc = gb_ihbj_opt_real(doc, "", "truncation_error", r->tail, p);
		if (rc == GB_OK)
			rc = gb_ihbj_opt_real(doc, "", "truncation_error_halving", r->halving, p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(acc, "/accuracy", "harmonics", json_integer(r->N), p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(acc, "/accuracy", "samples", json_integer(r->M), p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(acc, "/accuracy", "hill_harmonics",
					    json_integer(r->hill_N), p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(acc, "/accuracy", "hill_method", json_string(
				r->hill_arnoldi ? "arnoldi" : "spectrum"), p);
		if (rc == GB_OK)
			rc = gb_ihbj_opt_real(acc, "/accuracy", "hill_liouville_defect",
					      r->hill_liouville, p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(acc, "/accuracy", "hill_resolved",
					    json_boolean(r->hill_resolved), p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(acc, "/accuracy", "truncation_tol", j->truncation_tol, p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(acc, "/accuracy", "harmonics_chosen",
					    json_string(j->harmonics ? "given" : "automatic"), p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(acc, "/accuracy", "truncation_error_kind", json_string(
				"time-domain max-norm: content of the last eighth of the harmonics "
				"plus its geometric continuation (tail; null when they do not decay), "
				"and the distance to the N / 2 solution (halving; an upper bound)"), p);
		if (rc == GB_OK)
			rc = gb_ihbj_opt_real(acc, "/accuracy", "multiplier_error", r->mult_error, p);
		if (rc == GB_OK)
			rc = gb_ihbj_opt_real(acc, "/accuracy", "hill_error", r->hill_error, p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(acc, "/accuracy", "multipliers_trusted", json_string(
				!r->hill_resolved ||
				(r->mult_error >= 0 && !(r->hill_error < r->mult_error))
				? "floquet_multipliers" : "hill"), p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(acc, "/accuracy", "multiplier_error_kind", json_string(
				r->mult_error >= 0 ?
				"max |mu - mu_ref| over the best pairing of the three, mu_ref the "
				"multipliers of the orbit refined by shooting from the section state "
				"(Newton to 1e-11 on the q T map); multipliers_trusted names the "
				"result field with the smaller error" :
				"the shooting refinement failed: multiplier_error null, hill_error "
				"against the monodromy's multipliers"), p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(acc, "/accuracy", "coefficient_layout", json_string(
				"[a0, a1, b1, ..., aN, bN] of u(tau) = a0 + sum a_j cos(j w0 tau) + b_j "
				"sin(j w0 tau), w0 = eta / q; x2 = winding w0 tau + u2; x3 = x2'"), p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(cost, "/cost", "solve_s", r->wall_solve_s, p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(cost, "/cost", "hill_s", r->wall_hill_s, p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(cost, "/cost", "samples", json_integer((json_int_t)r->samples),
					    p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(cost, "/cost", "iterations_total",
					    json_integer(r->iterations_total), p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(cost, "/cost", "harmonics_tried", json_integer(o->trials), p);
	}
	if (rc == GB_OK)
		rc = gb_enc_set_new(acc, "/accuracy", "method",
				    json_string(j->shooting ? "shooting" : "ihb"), p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(acc, "/accuracy", "tol", j->tol, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(acc, "/accuracy", "tol_kind", json_string(
			j->shooting ? "max-norm of the Newton step on the section"
				    : "2-norm of the projected residual (the corrective vector)"), p);
	if (rc == GB_OK) {
		json_t *in = json_object();

		rc = gb_enc_set_new(acc, "/accuracy", "integrator", in, p);
		if (rc == GB_OK)
			rc = gb_integrator_encode(in, "/accuracy/integrator", &j->integ, p);
	}
	if (rc == GB_OK)
		rc = gb_enc_set_real(cost, "/cost", "wall_s", o->wall_s, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(cost, "/cost", "rhs_evals", json_integer((json_int_t)o->nfe), p);
	if (rc == GB_OK && j->shooting)
		rc = gb_enc_set_new(cost, "/cost", "iterations", json_integer(s->iterations), p);
	if (rc == GB_OK && j->cont)
		rc = gb_ihbj_enc_cont(j, &o->cont, o->pcheck, doc, acc, cost, p);
	if (rc == GB_OK)
		rc = gb_enc_dump(doc, result, len, p);
	json_decref(doc);
	return rc;
}

const gb_kind gb_kind_ihb = {
	.name = "ihb",
	.spec_size = sizeof(gb_ihbj),
	.parse = gb_ihbj_parse,
	.doc = "One periodic solution of period q T, stable or unstable, by incremental "
	       "harmonic balance (AFT, Galerkin, dense LU) or by shooting (Newton on the "
	       "q-th stroboscopic iterate), with its Floquet multipliers (monodromy) and, "
	       "for ihb, Hill's method; optionally its branch by continuation.",
	.fields = gb_ihb_rows,
	.clear = gb_ihbj_clear,
	.ntasks = NULL,
	.run_task = gb_ihbj_task,
	.free_task = gb_ihbj_out_free,
	.reduce = gb_ihbj_reduce,
};
