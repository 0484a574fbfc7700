/*
 * integrator.c: the "integrator" object of a job spec, shared by every kind that
 * integrates the model, and its canonical text.
 *
 *   {"error": E}                                  the service picks the method (kinds that
 *                                                 allow it; then the default)
 *   {"method": adaptive, "rtol", "atol", "hmax", "estimate"}
 *   {"method": "rk4", "h", "estimate"}
 *
 * Without "error" and without any method field the kind's default applies. A method field
 * given without "method" means dopri5. Fields of the other family of methods (h for an
 * adaptive one, rtol for rk4) are refused as unknown-field with a reason.
 */
#include "api/internal.h"

#include <stdio.h>
#include <string.h>

#define GB_INT_RTOL_MIN 1e-14         /* below this, round-off dominates the estimate */
#define GB_INT_RTOL_MAX 0.1
#define GB_INT_RTOL_DEFAULT 1e-10
#define GB_INT_ATOL_MAX 1.0
#define GB_INT_ATOL_DEFAULT 1e-12
#define GB_INT_H_PER_PERIOD 2000.0    /* default fixed step: T / 2000 */
#define GB_INT_STEPS_MAX 1e9          /* largest horizon / h of a fixed-step run */
#define GB_INT_ERROR_MIN 1e-13
#define GB_INT_ERROR_MAX 0.1

static const char *const keys_all[] = {
	"method", "rtol", "atol", "hmax", "h", "error", "estimate", NULL
};
static const char *const keys_no_estimate[] = {
	"method", "rtol", "atol", "hmax", "h", "error", NULL
};
static const char *const method_fields[] = {
	"method", "rtol", "atol", "hmax", "h", "estimate", NULL
};
static const char *const adaptive_only[] = {"rtol", "atol", "hmax", NULL};
static const char *const fixed_only[] = {"h", NULL};
const char *const gb_estimate_names[] = { "none", "prefix", "full", NULL };

/* 422 unknown-field for the first key of obj in list (fields of another family). */
static int reject_keys(const json_t *obj, const char *const list[],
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

static int parse_method(const json_t *obj, const gb_stepper_type **type, gb_problem *p)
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

static int parse_adaptive(const json_t *obj, double horizon, gb_integrator *in,
			  gb_problem *p)
{
	gb_ode_opts *o = &in->ode;

	if (gb_field_number_opt(obj, "/integrator", "rtol", GB_INT_RTOL_DEFAULT, &o->rtol,
				NULL, p))
		return -1;
	if (!(o->rtol >= GB_INT_RTOL_MIN && o->rtol <= GB_INT_RTOL_MAX))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/integrator/rtol",
				      "rtol = %.17g must be in [%g, %g]", o->rtol,
				      GB_INT_RTOL_MIN, GB_INT_RTOL_MAX);
	if (gb_field_number_opt(obj, "/integrator", "atol", GB_INT_ATOL_DEFAULT, &o->atol,
				NULL, p))
		return -1;
	if (!(o->atol > 0.0 && o->atol <= GB_INT_ATOL_MAX))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/integrator/atol",
				      "atol = %.17g must be in (0, %g]", o->atol,
				      GB_INT_ATOL_MAX);
	/* hmax 0 in gb_ode_opts means "no limit"; a spec that names it needs hmax > 0. */
	if (gb_field_number_opt(obj, "/integrator", "hmax", 0.0, &o->hmax, &in->has_hmax, p))
		return -1;
	if (in->has_hmax && !(o->hmax > 0.0))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/integrator/hmax",
				      "hmax = %.17g must be > 0", o->hmax);
	/* A tiny hmax forces at least horizon / hmax steps: the same cap as a fixed step. */
	if (in->has_hmax && !(horizon / o->hmax <= GB_INT_STEPS_MAX))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/integrator/hmax",
				      "the horizon / hmax = %.17g / %.17g is more than %g steps",
				      horizon, o->hmax, GB_INT_STEPS_MAX);
	o->h = 0.0;  /* automatic first step */
	return 0;
}

static int parse_fixed(const json_t *obj, double T, double horizon,
		       const char *horizon_ptr, gb_integrator *in, gb_problem *p)
{
	gb_ode_opts *o = &in->ode;
	int given;

	if (gb_field_number_opt(obj, "/integrator", "h", T / GB_INT_H_PER_PERIOD, &o->h,
				&given, p))
		return -1;
	if (!(o->h > 0.0 && o->h <= T))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/integrator/h",
				      "h = %.17g must be in (0, T], T = %.17g", o->h, T);
	if (!(horizon / o->h <= GB_INT_STEPS_MAX))
		return gb_problem_set(p, 422, "out-of-range", NULL,
				      given ? "/integrator/h" : horizon_ptr,
				      "the horizon / h = %.17g / %.17g is more than %g steps",
				      horizon, o->h, GB_INT_STEPS_MAX);
	o->rtol = 0.0;
	o->atol = 0.0;
	o->hmax = 0.0;
	return 0;
}

static int has_method_field(const json_t *obj)
{
	size_t i;

	for (i = 0; method_fields[i] != NULL; i++)
		if (json_object_get(obj, method_fields[i]) != NULL)
			return 1;
	return 0;
}

/* "error": the error-targeted mode. */
static int parse_error(const json_t *obj, const gb_integrator_rules *r, gb_integrator *in,
		       gb_problem *p)
{
	size_t i;

	for (i = 0; method_fields[i] != NULL; i++) {
		char ptr[64];

		if (json_object_get(obj, method_fields[i]) == NULL)
			continue;
		snprintf(ptr, sizeof ptr, "/integrator/%s", method_fields[i]);
		return gb_problem_set(p, 422, "unknown-field", NULL, ptr,
				      "%s does not apply with \"error\": the service then picks "
				      "the method and tolerances (give either error or a method)",
				      method_fields[i]);
	}
	if (gb_field_number_opt(obj, "/integrator", "error", r->default_error,
				&in->target_error, NULL, p))
		return -1;
	if (!(in->target_error >= GB_INT_ERROR_MIN && in->target_error <= GB_INT_ERROR_MAX))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/integrator/error",
				      "error = %.17g must be in [%g, %g]", in->target_error,
				      GB_INT_ERROR_MIN, GB_INT_ERROR_MAX);
	in->method = &gb_stepper_dop853;       /* what the core starts from */
	in->estimate = GB_ESTIMATE_FULL;
	in->ode.rtol = in->target_error / 10;
	in->ode.atol = in->target_error / 1000;
	return 0;
}

/* "estimate": "none" | "prefix" (default) | "full", with a named method. */
static int parse_estimate(const json_t *obj, gb_integrator *in, gb_problem *p)
{
	const json_t *v = json_object_get(obj, "estimate");
	size_t i;

	in->estimate = GB_ESTIMATE_PREFIX;
	if (v == NULL)
		return 0;
	if (json_is_string(v))
		for (i = 0; gb_estimate_names[i] != NULL; i++)
			if (strcmp(json_string_value(v), gb_estimate_names[i]) == 0) {
				in->estimate = (int)i;
				return 0;
			}
	return gb_problem_set(p, 422, json_is_string(v) ? "out-of-range" : "invalid-type",
			      NULL, "/integrator/estimate",
			      "estimate must be \"none\", \"prefix\" or \"full\"");
}

int gb_integrator_parse(const json_t *root, const gb_integrator_rules *r, double T,
			double horizon, const char *horizon_ptr, gb_integrator *in,
			gb_problem *p)
{
	const json_t *obj, *empty = NULL;
	const gb_stepper_type *type;
	int rc = -1;

	memset(in, 0, sizeof *in);
	if (gb_spec_object(root, "", "integrator", &obj, p))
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
	if (gb_field_check_keys(obj, "/integrator", r->estimate ? keys_all : keys_no_estimate,
				p))
		goto cleanup;
	if (json_object_get(obj, "error") != NULL && !r->allow_error) {
		gb_problem_set(p, 422, "unknown-field", NULL, "/integrator/error",
			       "this kind takes a method and its tolerances, not an error: a "
			       "global error over a sweep of long runs is not measured");
		goto cleanup;
	}
	/* Error-targeted (where allowed) unless some method field is given. */
	if (r->allow_error && (json_object_get(obj, "error") != NULL || !has_method_field(obj))) {
		rc = parse_error(obj, r, in, p);
		goto cleanup;
	}
	if (!has_method_field(obj)) {          /* the kind's default method */
		in->method = r->default_method;
		in->ode.rtol = r->default_rtol;
		in->ode.atol = r->default_rtol / 100;
		in->estimate = r->estimate ? GB_ESTIMATE_PREFIX : GB_ESTIMATE_NONE;
		rc = 0;
		goto cleanup;
	}
	if (r->estimate && parse_estimate(obj, in, p))
		goto cleanup;
	if (parse_method(obj, &type, p))
		goto cleanup;
	in->method = type;
	if (reject_keys(obj, type->adaptive ? fixed_only : adaptive_only, type, p))
		goto cleanup;
	if (type->adaptive ? parse_adaptive(obj, horizon, in, p)
			   : parse_fixed(obj, T, horizon, horizon_ptr, in, p))
		goto cleanup;
	in->ode.max_steps = 0;
	rc = 0;
cleanup:
	json_decref((json_t *)empty);
	return rc;
}

void gb_integrator_canonical(const gb_integrator *in, const gb_integrator_rules *r,
			     gb_strbuf *b)
{
	gb_strbuf_add(b, "\"integrator\":{");
	if (in->target_error > 0) {
		gb_spec_canon_num(b, "", "error", in->target_error);
	} else if (in->method->adaptive) {
		gb_spec_canon_num(b, "", "atol", in->ode.atol);
		if (r->estimate) {
			gb_strbuf_add(b, ",\"estimate\":\"");
			gb_strbuf_add(b, gb_estimate_names[in->estimate]);
			gb_strbuf_add(b, "\"");
		}
		if (in->has_hmax)
			gb_spec_canon_num(b, ",", "hmax", in->ode.hmax);
		gb_strbuf_add(b, ",\"method\":\"");
		gb_strbuf_add(b, in->method->name);
		gb_strbuf_add(b, "\"");
		gb_spec_canon_num(b, ",", "rtol", in->ode.rtol);
	} else {
		if (r->estimate) {
			gb_strbuf_add(b, "\"estimate\":\"");
			gb_strbuf_add(b, gb_estimate_names[in->estimate]);
			gb_strbuf_add(b, "\",");
		}
		gb_spec_canon_num(b, "", "h", in->ode.h);
		gb_strbuf_add(b, ",\"method\":\"");
		gb_strbuf_add(b, in->method->name);
		gb_strbuf_add(b, "\"");
	}
	gb_strbuf_add(b, "}");
}

gb_status gb_integrator_encode(json_t *acc, const char *base, const gb_integrator *in,
			       gb_problem *p)
{
	gb_status rc = gb_enc_set_new(acc, base, "method", json_string(in->method->name), p);

	if (rc == GB_OK && in->method->adaptive) {
		rc = gb_enc_set_real(acc, base, "rtol", in->ode.rtol, p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(acc, base, "atol", in->ode.atol, p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(acc, base, "tolerance", in->ode.rtol, p);
	} else if (rc == GB_OK) {
		rc = gb_enc_set_real(acc, base, "h", in->ode.h, p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(acc, base, "tolerance", json_null(), p);
	}
	return rc;
}
