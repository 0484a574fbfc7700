/*
 * simulate_spec.c: the simulate job spec, JSON -> gb_simulate_spec, and its canonical text.
 *
 *   {"kind":"simulate",
 *    "model": {J11 J12 J13 J22 J23 J33 k1 k2 gamma eta},  default: the paper's, gamma 2.7
 *    "initial": [x1, x2, x3],                             default [1, 3, 0]
 *    "t_end": > 0, <= 1e7,                                default 20 T, T = 2 pi / eta
 *    "transient": 0 <= transient < t_end,                 default 0
 *    "integrator": {"error": 1e-6}                               (default: the service
 *                                                                  picks the method)
 *    "integrator": {"method": "dopri5", "rtol", "atol", "hmax",  (adaptive methods;
 *                   "estimate": "none"|"prefix"|"full"}           estimate default prefix)
 *               or {"method": "rk4", "h"}                          (fixed-step methods)
 *                  (t_end / h and t_end / hmax at most 1e9 steps)
 *    "output": {"max_points": 2 .. GB_SIMULATE_MAX_POINTS_LIMIT}}
 *
 * Validation order, so that the first error reported is deterministic: at each level the
 * unknown keys first (in document order), then the known fields in the order above;
 * inside an object, its fields in the order listed. The model is read first because the
 * defaults and bounds of the times and of h depend on its period.
 *
 * The canonical text writes every field, defaults included, keys sorted bytewise at
 * every level (the order below is that sort, checked by the tests), numbers by
 * gb_canon_double. It is itself a spec that parses back to the same text.
 */
#include "api/internal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core/model.h"
#include "core/ode.h"

#define GB_SIM_T_END_MAX 1e7          /* largest t_end: bounds the work of one job */
#define GB_SIM_PERIODS_DEFAULT 20.0   /* default t_end, in forcing periods */
#define GB_SIM_RTOL_MIN 1e-14         /* below this, round-off dominates the estimate */
#define GB_SIM_RTOL_MAX 0.1
#define GB_SIM_RTOL_DEFAULT 1e-10
#define GB_SIM_ATOL_MAX 1.0
#define GB_SIM_ATOL_DEFAULT 1e-12
#define GB_SIM_H_PER_PERIOD 2000.0    /* default fixed step: T / 2000 */
#define GB_SIM_STEPS_MAX 1e9          /* largest t_end / h of a fixed-step run */
#define GB_SIM_ERROR_DEFAULT 1e-6     /* the default: an error-targeted run to 1e-6 */
#define GB_SIM_ERROR_MIN 1e-13
#define GB_SIM_ERROR_MAX 0.1

static const char *const gb_sim_keys[] = {
	"kind", "model", "initial", "t_end", "transient", "integrator", "output", NULL
};
static const char *const gb_sim_integrator_keys[] = {
	"method", "rtol", "atol", "hmax", "h", "error", "estimate", NULL
};
/* With "error" the core picks the method: no method field applies. */
static const char *const gb_sim_method_fields[] = {
	"method", "rtol", "atol", "hmax", "h", "estimate", NULL
};
static const char *const gb_sim_estimate_names[] = { "none", "prefix", "full", NULL };
static const char *const gb_sim_adaptive_only[] = {"rtol", "atol", "hmax", NULL};
static const char *const gb_sim_fixed_only[] = {"h", NULL};
static const char *const gb_sim_output_keys[] = {"max_points", NULL};

/* root[key] when it is an object or absent (*out NULL); 422 invalid-type otherwise. */
static int gb_sim_object(const json_t *root, const char *key, const json_t **out,
			 gb_problem *p)
{
	const json_t *v = json_object_get(root, key);
	char ptr[64];

	*out = v;
	if (v == NULL || json_is_object(v))
		return 0;
	snprintf(ptr, sizeof ptr, "/%s", key);
	return gb_problem_set(p, 422, "invalid-type", NULL, ptr,
			      "%s must be an object, not %s", ptr, gb_json_type_name(v));
}

static int gb_sim_parse_model(const json_t *root, gb_model *m, gb_problem *p)
{
	const char *known[GB_MODEL_NFIELDS + 1];
	const json_t *obj;
	gb_error err = {0};
	char ptr[sizeof err.field + 1];
	int i;

	gb_model_init_paper(m);
	if (gb_sim_object(root, "model", &obj, p))
		return -1;
	if (obj != NULL) {
		for (i = 0; i < GB_MODEL_NFIELDS; i++)
			known[i] = gb_model_field_names[i];
		known[GB_MODEL_NFIELDS] = NULL;
		if (gb_field_check_keys(obj, "/model", known, p))
			return -1;
		for (i = 0; i < GB_MODEL_NFIELDS; i++) {
			double *f = gb_model_field(m, i);
			if (gb_field_number_opt(obj, "/model", known[i], *f, f, NULL, p))
				return -1;
		}
	}
	if (gb_model_check(m, &err) != GB_OK) {
		/* err.field is spec-relative ("model/J11", "model"): a pointer without the "/". */
		snprintf(ptr, sizeof ptr, "/%s", err.field[0] ? err.field : "model");
		return gb_problem_set(p, 422, "invalid-physics", NULL, ptr, "%s", err.msg);
	}
	return 0;
}

static int gb_sim_parse_initial(const json_t *root, double x[3], gb_problem *p)
{
	const json_t *v = json_object_get(root, "initial");
	char ptr[32];
	size_t i;

	x[0] = 1.0;
	x[1] = 3.0;
	x[2] = 0.0;
	if (v == NULL)
		return 0;
	if (!json_is_array(v))
		return gb_problem_set(p, 422, "invalid-type", NULL, "/initial",
				      "/initial must be an array of 3 numbers, not %s",
				      gb_json_type_name(v));
	if (json_array_size(v) != 3)
		return gb_problem_set(p, 422, "invalid-type", NULL, "/initial",
				      "/initial must hold exactly 3 numbers (alpha_dot, beta, "
				      "beta_dot), not %zu", json_array_size(v));
	for (i = 0; i < 3; i++) {
		gb_pointer_index(ptr, sizeof ptr, "/initial", i);
		if (gb_field_number(json_array_get(v, i), ptr, &x[i], p))
			return -1;
	}
	return 0;
}

/* The initial state against the model: bounded, with a finite right-hand side. */
static int gb_sim_check_initial(const gb_simulate_spec *s, gb_problem *p)
{
	gb_error err = {0};
	char ptr[sizeof err.field + 1];

	if (gb_model_check_state(&s->model, s->initial, "initial", &err) == GB_OK)
		return 0;
	snprintf(ptr, sizeof ptr, "/%s", err.field);
	return gb_problem_set(p, 422, "out-of-range", NULL, ptr, "%s", err.msg);
}

/* t_end and transient, after the model (their default and bounds use the period T). */
static int gb_sim_parse_times(const json_t *root, gb_simulate_job *sj, gb_problem *p)
{
	gb_simulate_spec *s = &sj->spec;
	double T = sj->period, sections;
	int given;

	if (gb_field_number_opt(root, "", "t_end", GB_SIM_PERIODS_DEFAULT * T, &s->t_end,
				&given, p))
		return -1;
	if (!(s->t_end > 0.0 && s->t_end <= GB_SIM_T_END_MAX))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/t_end",
				      "%st_end = %.17g must be > 0 and <= %g",
				      given ? "" : "the default 20 T: ", s->t_end,
				      GB_SIM_T_END_MAX);
	if (gb_field_number_opt(root, "", "transient", 0.0, &s->transient, NULL, p))
		return -1;
	if (!(s->transient >= 0.0 && s->transient < s->t_end))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/transient",
				      "transient = %.17g must be >= 0 and < t_end = %.17g",
				      s->transient, s->t_end);
	/*
	 * Every section time n T in [transient, t_end] is returned: bound their number as
	 * the trajectory's, or a fast forcing would ask for more points than memory holds.
	 */
	sections = floor(s->t_end / T) - ceil(s->transient / T) + 1.0;
	if (sections > (double)GB_SIMULATE_MAX_POINTS_LIMIT)
		return gb_problem_set(p, 422, "out-of-range", NULL, "/t_end",
				      "the run crosses %.0f section times tau = n T (T = %.17g), "
				      "more than the %d that a result holds: shorten t_end or "
				      "raise transient", sections, T, GB_SIMULATE_MAX_POINTS_LIMIT);
	return 0;
}

/* 422 unknown-field for the first key of obj in list (fields of another kind of method). */
static int gb_sim_reject_keys(const json_t *obj, const char *const list[],
			      const gb_stepper_type *type, gb_problem *p)
{
	char ptr[64];
	size_t i;

	for (i = 0; list[i] != NULL; i++) {
		if (json_object_get(obj, list[i]) == NULL)
			continue;
		snprintf(ptr, sizeof ptr, "/integrator/%s", list[i]);
		return gb_problem_set(p, 422, "unknown-field", NULL, ptr,
				      "%s does not apply to method %s (%s: %s)", list[i],
				      type->name, type->adaptive ? "an adaptive method"
				      : "a fixed-step method", type->adaptive
				      ? "set rtol, atol, hmax" : "set h");
	}
	return 0;
}

static int gb_sim_parse_method(const json_t *obj, const gb_stepper_type **type,
			       gb_problem *p)
{
	const json_t *v = json_object_get(obj, "method");
	char names[256] = "";
	size_t i, n = 0;

	*type = &gb_stepper_dopri5;
	if (v == NULL)
		return 0;
	if (!json_is_string(v))
		return gb_problem_set(p, 422, "invalid-type", NULL, "/integrator/method",
				      "/integrator/method must be a string, not %s",
				      gb_json_type_name(v));
	*type = gb_stepper_find(json_string_value(v));
	if (*type != NULL)
		return 0;
	for (i = 0; gb_stepper_names[i] != NULL && n < sizeof names; i++)
		n += (size_t)snprintf(names + n, sizeof names - n, "%s%s", i ? ", " : "",
				      gb_stepper_names[i]);
	return gb_problem_set(p, 422, "out-of-range", NULL, "/integrator/method",
			      "unknown method \"%.100s\" (available: %s)",
			      json_string_value(v), names);
}

static int gb_sim_parse_adaptive(const json_t *obj, gb_simulate_job *sj, gb_problem *p)
{
	gb_ode_opts *o = &sj->spec.ode;

	if (gb_field_number_opt(obj, "/integrator", "rtol", GB_SIM_RTOL_DEFAULT, &o->rtol,
				NULL, p))
		return -1;
	if (!(o->rtol >= GB_SIM_RTOL_MIN && o->rtol <= GB_SIM_RTOL_MAX))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/integrator/rtol",
				      "rtol = %.17g must be in [%g, %g]", o->rtol,
				      GB_SIM_RTOL_MIN, GB_SIM_RTOL_MAX);
	if (gb_field_number_opt(obj, "/integrator", "atol", GB_SIM_ATOL_DEFAULT, &o->atol,
				NULL, p))
		return -1;
	if (!(o->atol > 0.0 && o->atol <= GB_SIM_ATOL_MAX))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/integrator/atol",
				      "atol = %.17g must be in (0, %g]", o->atol,
				      GB_SIM_ATOL_MAX);
	/* hmax 0 in gb_ode_opts means "no limit"; a spec that names it needs hmax > 0. */
	if (gb_field_number_opt(obj, "/integrator", "hmax", 0.0, &o->hmax, &sj->has_hmax, p))
		return -1;
	if (sj->has_hmax && !(o->hmax > 0.0))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/integrator/hmax",
				      "hmax = %.17g must be > 0", o->hmax);
	/* A tiny hmax forces at least t_end / hmax steps: the same cap as a fixed step. */
	if (sj->has_hmax && !(sj->spec.t_end / o->hmax <= GB_SIM_STEPS_MAX))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/integrator/hmax",
				      "t_end / hmax = %.17g / %.17g is more than %g steps",
				      sj->spec.t_end, o->hmax, GB_SIM_STEPS_MAX);
	o->h = 0.0;  /* automatic first step */
	return 0;
}

static int gb_sim_parse_fixed(const json_t *obj, gb_simulate_job *sj, gb_problem *p)
{
	gb_ode_opts *o = &sj->spec.ode;
	double T = sj->period;
	int given;

	if (gb_field_number_opt(obj, "/integrator", "h", T / GB_SIM_H_PER_PERIOD, &o->h,
				&given, p))
		return -1;
	if (!(o->h > 0.0 && o->h <= T))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/integrator/h",
				      "h = %.17g must be in (0, T], T = %.17g", o->h, T);
	if (!(sj->spec.t_end / o->h <= GB_SIM_STEPS_MAX))
		return gb_problem_set(p, 422, "out-of-range", NULL,
				      given ? "/integrator/h" : "/t_end",
				      "t_end / h = %.17g / %.17g is more than %g steps",
				      sj->spec.t_end, o->h, GB_SIM_STEPS_MAX);
	o->rtol = 0.0;
	o->atol = 0.0;
	o->hmax = 0.0;
	return 0;
}

static int gb_sim_has_method_field(const json_t *obj)
{
	size_t i;

	for (i = 0; gb_sim_method_fields[i] != NULL; i++)
		if (json_object_get(obj, gb_sim_method_fields[i]) != NULL)
			return 1;
	return 0;
}

/* "error": the error-targeted mode (the default when no method is named). */
static int gb_sim_parse_error(const json_t *obj, gb_simulate_job *sj, gb_problem *p)
{
	gb_simulate_spec *s = &sj->spec;
	size_t i;

	for (i = 0; gb_sim_method_fields[i] != NULL; i++) {
		char ptr[64];

		if (json_object_get(obj, gb_sim_method_fields[i]) == NULL)
			continue;
		snprintf(ptr, sizeof ptr, "/integrator/%s", gb_sim_method_fields[i]);
		return gb_problem_set(p, 422, "unknown-field", NULL, ptr,
				      "%s does not apply with \"error\": the service then picks "
				      "the method and tolerances (give either error or a method)",
				      gb_sim_method_fields[i]);
	}
	if (gb_field_number_opt(obj, "/integrator", "error", GB_SIM_ERROR_DEFAULT,
				&s->target_error, NULL, p))
		return -1;
	if (!(s->target_error >= GB_SIM_ERROR_MIN && s->target_error <= GB_SIM_ERROR_MAX))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/integrator/error",
				      "error = %.17g must be in [%g, %g]", s->target_error,
				      GB_SIM_ERROR_MIN, GB_SIM_ERROR_MAX);
	s->method = &gb_stepper_dop853;       /* what the core starts from */
	s->estimate = GB_ESTIMATE_FULL;
	s->ode.rtol = s->target_error / 10;
	s->ode.atol = s->target_error / 1000;
	return 0;
}

/* "estimate": "none" | "prefix" (default) | "full", with a named method. */
static int gb_sim_parse_estimate(const json_t *obj, gb_simulate_job *sj, gb_problem *p)
{
	const json_t *v = json_object_get(obj, "estimate");
	size_t i;

	sj->spec.estimate = GB_ESTIMATE_PREFIX;
	if (v == NULL)
		return 0;
	if (json_is_string(v))
		for (i = 0; gb_sim_estimate_names[i] != NULL; i++)
			if (strcmp(json_string_value(v), gb_sim_estimate_names[i]) == 0) {
				sj->spec.estimate = (int)i;
				return 0;
			}
	return gb_problem_set(p, 422, json_is_string(v) ? "out-of-range" : "invalid-type",
			      NULL, "/integrator/estimate",
			      "estimate must be \"none\", \"prefix\" or \"full\"");
}

static int gb_sim_parse_integrator(const json_t *root, gb_simulate_job *sj, gb_problem *p)
{
	const json_t *obj, *empty = NULL;
	const gb_stepper_type *type;
	int rc = -1;

	if (gb_sim_object(root, "integrator", &obj, p))
		goto cleanup;
	if (obj == NULL) {
		/* An absent integrator reads as {}: one path for defaults and values. */
		empty = json_object();
		if (empty == NULL) {
			gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
			goto cleanup;
		}
		obj = empty;
	}
	if (gb_field_check_keys(obj, "/integrator", gb_sim_integrator_keys, p))
		goto cleanup;
	/* Error-targeted unless some method field is given (then the method defaults to
	 * dopri5); "error" together with method fields is refused by gb_sim_parse_error. */
	if (json_object_get(obj, "error") != NULL || !gb_sim_has_method_field(obj)) {
		rc = gb_sim_parse_error(obj, sj, p);
		goto cleanup;
	}
	if (gb_sim_parse_estimate(obj, sj, p))
		goto cleanup;
	if (gb_sim_parse_method(obj, &type, p))
		goto cleanup;
	sj->spec.method = type;
	if (gb_sim_reject_keys(obj, type->adaptive ? gb_sim_fixed_only : gb_sim_adaptive_only,
			       type, p))
		goto cleanup;
	if (type->adaptive ? gb_sim_parse_adaptive(obj, sj, p) : gb_sim_parse_fixed(obj, sj, p))
		goto cleanup;
	sj->spec.ode.max_steps = 0;
	rc = 0;
cleanup:
	json_decref((json_t *)empty);
	return rc;
}

static int gb_sim_parse_output(const json_t *root, gb_simulate_spec *s, gb_problem *p)
{
	const json_t *obj;
	double d;

	s->max_points = GB_SIMULATE_MAX_POINTS_DEFAULT;
	if (gb_sim_object(root, "output", &obj, p))
		return -1;
	if (obj == NULL)
		return 0;
	if (gb_field_check_keys(obj, "/output", gb_sim_output_keys, p))
		return -1;
	if (gb_field_number_opt(obj, "/output", "max_points", GB_SIMULATE_MAX_POINTS_DEFAULT,
				&d, NULL, p))
		return -1;
	if (d != floor(d))
		return gb_problem_set(p, 422, "invalid-type", NULL, "/output/max_points",
				      "max_points = %.17g must be an integer", d);
	if (!(d >= 2.0 && d <= (double)GB_SIMULATE_MAX_POINTS_LIMIT))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/output/max_points",
				      "max_points = %.17g must be in [2, %d]", d,
				      GB_SIMULATE_MAX_POINTS_LIMIT);
	s->max_points = (size_t)d;
	return 0;
}

int gb_simulate_job_parse(const json_t *root, gb_simulate_job *sj, gb_problem *p)
{
	memset(sj, 0, sizeof *sj);
	if (gb_field_check_keys(root, "", gb_sim_keys, p))
		return -1;
	if (gb_sim_parse_model(root, &sj->spec.model, p))
		return -1;
	sj->period = gb_model_period(&sj->spec.model);
	if (gb_sim_parse_initial(root, sj->spec.initial, p))
		return -1;
	if (gb_sim_check_initial(&sj->spec, p))
		return -1;
	if (gb_sim_parse_times(root, sj, p))
		return -1;
	if (gb_sim_parse_integrator(root, sj, p))
		return -1;
	return gb_sim_parse_output(root, &sj->spec, p);
}

/* "key":value for a double, with the separator before it. */
static void gb_sim_canon_num(gb_strbuf *b, const char *sep, const char *key, double d)
{
	gb_strbuf_add(b, sep);
	gb_strbuf_add(b, "\"");
	gb_strbuf_add(b, key);
	gb_strbuf_add(b, "\":");
	gb_strbuf_add_double(b, d);
}

/* The model's fields in bytewise key order (J.. before eta, gamma, k1, k2). */
static void gb_sim_canon_model(const gb_model *m, gb_strbuf *b)
{
	int order[GB_MODEL_NFIELDS], i, j, t;

	for (i = 0; i < GB_MODEL_NFIELDS; i++)
		order[i] = i;
	for (i = 1; i < GB_MODEL_NFIELDS; i++)
		for (j = i; j > 0 && strcmp(gb_model_field_names[order[j - 1]],
					    gb_model_field_names[order[j]]) > 0; j--) {
			t = order[j];
			order[j] = order[j - 1];
			order[j - 1] = t;
		}
	gb_strbuf_add(b, "\"model\":{");
	for (i = 0; i < GB_MODEL_NFIELDS; i++)
		gb_sim_canon_num(b, i ? "," : "", gb_model_field_names[order[i]],
				 *gb_model_field((gb_model *)m, order[i]));
	gb_strbuf_add(b, "}");
}

void gb_simulate_job_canonical(const gb_simulate_job *sj, gb_strbuf *b)
{
	const gb_simulate_spec *s = &sj->spec;
	char num[32];
	int i;

	gb_strbuf_add(b, "{\"initial\":[");
	for (i = 0; i < 3; i++) {
		gb_strbuf_add(b, i ? "," : "");
		gb_strbuf_add_double(b, s->initial[i]);
	}
	gb_strbuf_add(b, "],\"integrator\":{");
	if (s->target_error > 0) {
		gb_sim_canon_num(b, "", "error", s->target_error);
	} else if (s->method->adaptive) {
		gb_sim_canon_num(b, "", "atol", s->ode.atol);
		gb_strbuf_add(b, ",\"estimate\":\"");
		gb_strbuf_add(b, gb_sim_estimate_names[s->estimate]);
		gb_strbuf_add(b, "\"");
		if (sj->has_hmax)
			gb_sim_canon_num(b, ",", "hmax", s->ode.hmax);
		gb_strbuf_add(b, ",\"method\":\"");
		gb_strbuf_add(b, s->method->name);
		gb_strbuf_add(b, "\"");
		gb_sim_canon_num(b, ",", "rtol", s->ode.rtol);
	} else {
		gb_strbuf_add(b, "\"estimate\":\"");
		gb_strbuf_add(b, gb_sim_estimate_names[s->estimate]);
		gb_strbuf_add(b, "\"");
		gb_sim_canon_num(b, ",", "h", s->ode.h);
		gb_strbuf_add(b, ",\"method\":\"");
		gb_strbuf_add(b, s->method->name);
		gb_strbuf_add(b, "\"");
	}
	gb_strbuf_add(b, "},\"kind\":\"simulate\",");
	gb_sim_canon_model(&s->model, b);
	snprintf(num, sizeof num, "%zu", s->max_points);
	gb_strbuf_add(b, ",\"output\":{\"max_points\":");
	gb_strbuf_add(b, num);
	gb_strbuf_add(b, "}");
	gb_sim_canon_num(b, ",", "t_end", s->t_end);
	gb_sim_canon_num(b, ",", "transient", s->transient);
	gb_strbuf_add(b, "}");
}
