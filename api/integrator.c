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
#include "api/desc.h"

#include <math.h>
#include <stddef.h>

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
/* The methods of each family (tests/api check them against gb_stepper_names). */
const char *const gb_adaptive_names[] = {
	"dopri5", "dop853", "rk8pd", "rkf45", "rkck", "msadams", "msbdf", "taylor", NULL
};
const char *const gb_fixed_names[] = { "rk4", NULL };

/* ---- the rows (relative to a gb_integrator) ----------------------------------------- */

/* h in (0, T], and the horizon / h at most GB_INT_STEPS_MAX steps. */
static int check_h(gb_fctx *c, const gb_fdesc *f, const char *ptr, gb_problem *p)
{
	const gb_integrator *in = c->spec;
	int given = json_object_get(json_object_get(c->root, "integrator"), "h") != NULL;

	if (!(in->ode.h <= c->T))
		return gb_problem_set(p, 422, "out-of-range", NULL, ptr,
				      "h = %.17g must be in (0, T], T = %.17g", in->ode.h, c->T);
	if (!(c->horizon / in->ode.h <= GB_INT_STEPS_MAX))
		return gb_problem_set(p, 422, "out-of-range", NULL,
				      given ? ptr : c->horizon_ptr,
				      "the horizon / h = %.17g / %.17g is more than %g steps",
				      c->horizon, in->ode.h, GB_INT_STEPS_MAX);
	return 0;
}

/* A tiny hmax forces at least horizon / hmax steps: the same cap as a fixed step. */
static int check_hmax(gb_fctx *c, const gb_fdesc *f, const char *ptr, gb_problem *p)
{
	const gb_integrator *in = c->spec;

	if (in->has_hmax && !(c->horizon / in->ode.hmax <= GB_INT_STEPS_MAX))
		return gb_problem_set(p, 422, "out-of-range", NULL, ptr,
				      "the horizon / hmax = %.17g / %.17g is more than %g steps",
				      c->horizon, in->ode.hmax, GB_INT_STEPS_MAX);
	return 0;
}

static double default_h(const gb_fdesc *f, const gb_fctx *c)
{
	return c->T / GB_INT_H_PER_PERIOD;
}

#define ROW_ERROR \
	{ .name = "error", .type = GB_F_NUMBER, .off = offsetof(gb_integrator, target_error), \
	  .flags = GB_FD_MIN | GB_FD_MAX, .lo = GB_INT_ERROR_MIN, .hi = GB_INT_ERROR_MAX, \
	  .dflt = 1e-6, .doc = "The global error wanted over the job's horizon (max over " \
	  "the section points, in the state's units). The service picks the method and " \
	  "tolerances (taylor for an error of at most 1e-3, the fastest there on the " \
	  "benchmark, dop853 above; rtol = error/100, tightened until the measured error is " \
	  "below the request) and says in the accuracy block what it picked, what it measured and " \
	  "whether the request was met; a chaotic run that outlives its predictability " \
	  "horizon cannot meet it, and the accuracy block says so.", \
	  .form = "{\"hint\":\"target (no method)\"}" }
#define ROW_METHOD(names_, dflt_, doc_) \
	{ .name = "method", .type = GB_F_ENUM, .off = offsetof(gb_integrator, method_ix), \
	  .names = (names_), .dflt = (dflt_), .doc = (doc_) }
#define ROW_ADAPTIVE_METHOD ROW_METHOD(gb_adaptive_names, 0, "dopri5, dop853: this " \
	"project's Dormand-Prince pairs; rk8pd, rkf45, rkck, msadams, msbdf: GSL's odeiv2 " \
	"methods run by GSL's own control and evolve loop (msbdf for stiff, strongly damped " \
	"parameters); taylor: Taylor series of the model's own equations, of adaptive " \
	"order (ceil(-ln rtol) + 1) and step, with dense output from the series (simulate " \
	"and bifurcation jobs). A tolerance given without a method means dopri5.")
#define ROW_FIXED_METHOD ROW_METHOD(gb_fixed_names, 0, "The classical Runge-Kutta method " \
	"of order 4 with a fixed step.")
#define ROW_RTOL \
	{ .name = "rtol", .type = GB_F_NUMBER, .off = offsetof(gb_integrator, ode.rtol), \
	  .flags = GB_FD_MIN | GB_FD_MAX, .lo = GB_INT_RTOL_MIN, .hi = GB_INT_RTOL_MAX, \
	  .dflt = GB_INT_RTOL_DEFAULT, .doc = "Relative tolerance (default 1e-10 with a " \
	  "method named; without any method field the kind's default applies).", \
	  .form = "{\"placeholder\":\"\"}" }
#define ROW_ATOL \
	{ .name = "atol", .type = GB_F_NUMBER, .off = offsetof(gb_integrator, ode.atol), \
	  .flags = GB_FD_MIN | GB_FD_MIN_OPEN | GB_FD_MAX, .lo = 0, .hi = GB_INT_ATOL_MAX, \
	  .dflt = GB_INT_ATOL_DEFAULT, .doc = "Absolute tolerance.", \
	  .form = "{\"placeholder\":\"\"}" }
#define ROW_HMAX \
	{ .name = "hmax", .type = GB_F_NUMBER, .off = offsetof(gb_integrator, ode.hmax), \
	  .flags = GB_FD_MIN | GB_FD_MIN_OPEN | GB_FD_OPTIONAL, .lo = 0, \
	  .given_off = offsetof(gb_integrator, has_hmax), .check = check_hmax, \
	  .doc = "Largest step; no limit when omitted. The job's horizon / hmax at most 1e9.", \
	  .form = "{\"more\":true}" }
#define ROW_H \
	{ .name = "h", .type = GB_F_NUMBER, .off = offsetof(gb_integrator, ode.h), \
	  .flags = GB_FD_MIN | GB_FD_MIN_OPEN, .lo = 0, .dflt_rule = default_h, \
	  .dflt_doc = "T / 2000", .check = check_h, .doc = "Step, in (0, T] (T = 2 pi / " \
	  "eta); the job's horizon / h at most 1e9.", \
	  .form = "{\"label\":\"h (rk4)\",\"placeholder\":\"T/2000\"}" }
#define ROW_ESTIMATE \
	{ .name = "estimate", .type = GB_F_ENUM, .off = offsetof(gb_integrator, estimate), \
	  .names = gb_estimate_names, .dflt = GB_ESTIMATE_PREFIX, .doc = "Global error " \
	  "estimate from a companion run at a hundredth of the tolerance (fixed steps: half " \
	  "the step): 'full' over the whole horizon (about 1.8x the cost with dop853), " \
	  "'prefix' over max(4 T, t_end/4) extrapolated to t_end, 'none' for local error " \
	  "estimates only.", .form = "{\"more\":true}" }

static const gb_fdesc rows_error[] = { ROW_ERROR, { .name = NULL } };
static const gb_fdesc rows_adaptive_est[] = {
	ROW_ADAPTIVE_METHOD, ROW_RTOL, ROW_ATOL, ROW_HMAX, ROW_ESTIMATE, { .name = NULL }
};
static const gb_fdesc rows_adaptive[] = {
	ROW_ADAPTIVE_METHOD, ROW_RTOL, ROW_ATOL, ROW_HMAX, { .name = NULL }
};
static const gb_fdesc rows_fixed_est[] = { ROW_FIXED_METHOD, ROW_H, ROW_ESTIMATE,
					   { .name = NULL } };
static const gb_fdesc rows_fixed[] = { ROW_FIXED_METHOD, ROW_H, { .name = NULL } };

/* The schema names of the families, with and without the estimate field. */
#define GB_INT_SCHEMA_ERROR "ErrorTargetedIntegrator"
#define GB_INT_SCHEMA_ADAPTIVE_EST "AdaptiveIntegrator"
#define GB_INT_SCHEMA_FIXED_EST "FixedStepIntegrator"
#define GB_INT_SCHEMA_ADAPTIVE "AdaptiveMethod"
#define GB_INT_SCHEMA_FIXED "FixedStepMethod"

/* ---- parsing ------------------------------------------------------------------------ */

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

static int has_method_field(const json_t *obj)
{
	size_t i;

	for (i = 0; method_fields[i] != NULL; i++)
		if (json_object_get(obj, method_fields[i]) != NULL)
			return 1;
	return 0;
}

/* "error": the error-targeted mode. */
static int parse_error(const json_t *obj, gb_fctx *c, gb_integrator *in, gb_problem *p)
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
	if (gb_desc_parse(rows_error, obj, "/integrator", c, p))
		return -1;
	in->method = gb_simulate_pick(in->target_error);   /* what the core runs */
	in->estimate = GB_ESTIMATE_FULL;
	in->ode.rtol = fmax(1e-13, in->target_error / GB_SIMULATE_START_RATIO);
	in->ode.atol = in->ode.rtol / 100;
	return 0;
}

/* The index of name in names (0 when absent: validated before). */
static int name_index(const char *const names[], const char *name)
{
	int i;

	for (i = 0; names[i] != NULL; i++)
		if (strcmp(names[i], name) == 0)
			return i;
	return 0;
}

/* obj (never NULL) under rules r, the outer context c giving T and the horizon. */
static int parse_obj(const json_t *obj, const gb_integrator_rules *r, const gb_fctx *outer,
		     gb_integrator *in, gb_problem *p)
{
	gb_fctx c = *outer;
	const gb_stepper_type *type;
	const gb_fdesc *rows;

	c.spec = in;
	if (gb_field_check_keys(obj, "/integrator", r->estimate ? keys_all : keys_no_estimate,
				p))
		return -1;
	if (json_object_get(obj, "error") != NULL && !r->allow_error)
		return gb_problem_set(p, 422, "unknown-field", NULL, "/integrator/error",
				      "this kind takes a method and its tolerances, not an "
				      "error: a global error over a sweep of long runs is not "
				      "measured");
	/* Error-targeted (where allowed) unless some method field is given. */
	if (r->allow_error && (json_object_get(obj, "error") != NULL || !has_method_field(obj)))
		return parse_error(obj, &c, in, p);
	if (!has_method_field(obj)) {          /* the kind's default method */
		in->method = r->default_method;
		in->method_ix = name_index(gb_adaptive_names, in->method->name);
		in->ode.rtol = r->default_rtol;
		in->ode.atol = r->default_rtol / 100;
		in->estimate = r->estimate ? GB_ESTIMATE_PREFIX : GB_ESTIMATE_NONE;
		return 0;
	}
	if (parse_method(obj, &type, p))
		return -1;
	if (reject_keys(obj, type->adaptive ? fixed_only : adaptive_only, type, p))
		return -1;
	rows = type->adaptive ? (r->estimate ? rows_adaptive_est : rows_adaptive)
			      : (r->estimate ? rows_fixed_est : rows_fixed);
	if (gb_desc_parse(rows, obj, "/integrator", &c, p))
		return -1;
	in->method = type;
	in->method_ix = name_index(type->adaptive ? gb_adaptive_names : gb_fixed_names,
				   type->name);
	if (type->adaptive) {
		in->ode.h = 0.0;   /* automatic first step */
	} else {
		in->ode.rtol = 0.0;
		in->ode.atol = 0.0;
		in->ode.hmax = 0.0;
	}
	in->ode.max_steps = 0;
	return 0;
}

static int gb_fc_integrator_parse(const json_t *root, const char *base, const gb_fdesc *f,
				  gb_fctx *c, gb_problem *p)
{
	const gb_integrator_rules *r = f->arg;
	gb_integrator *in = GB_FD_AT(c->spec, f->off, gb_integrator);
	const json_t *obj;
	json_t *empty;
	int rc;

	(void)base;
	memset(in, 0, sizeof *in);
	/* An absent integrator reads as {}: one path for defaults and values. */
	if (gb_spec_object_or_empty(root, "integrator", &obj, &empty, p))
		return -1;
	c->horizon = r->horizon(c);
	c->horizon_ptr = r->horizon_ptr;
	rc = parse_obj(obj, r, c, in, p);
	json_decref(empty);
	return rc;
}

/* ---- canonical text and schemas -------------------------------------------------------- */

static const gb_fdesc *family_rows(const gb_integrator *in, const gb_integrator_rules *r)
{
	if (in->target_error > 0)
		return rows_error;
	if (in->method->adaptive)
		return r->estimate ? rows_adaptive_est : rows_adaptive;
	return r->estimate ? rows_fixed_est : rows_fixed;
}

static int gb_fc_integrator_canonical(const gb_fdesc *f, const void *spec, gb_strbuf *b)
{
	const gb_integrator *in = GB_FD_AT(spec, f->off, const gb_integrator);

	gb_desc_canonical(family_rows(in, f->arg), NULL, in, b);
	return 1;
}

static json_t *ref(const char *name)
{
	char buf[128];

	snprintf(buf, sizeof buf, "#/components/schemas/%s", name);
	return json_pack("{s:s}", "$ref", buf);
}

static json_t *gb_fc_integrator_schema(const gb_fdesc *f)
{
	const gb_integrator_rules *r = f->arg;
	json_t *any = json_array();

	if (any == NULL)
		return NULL;
	if (r->allow_error)
		json_array_append_new(any, ref(GB_INT_SCHEMA_ERROR));
	json_array_append_new(any, ref(r->estimate ? GB_INT_SCHEMA_ADAPTIVE_EST
						   : GB_INT_SCHEMA_ADAPTIVE));
	json_array_append_new(any, ref(r->estimate ? GB_INT_SCHEMA_FIXED_EST
						   : GB_INT_SCHEMA_FIXED));
	/* anyOf: {} and a tolerance without a method are valid under more than one */
	return json_pack("{s:o}", "anyOf", any);
}

const gb_fcustom gb_fc_integrator = { gb_fc_integrator_parse, gb_fc_integrator_canonical,
				      gb_fc_integrator_schema };

int gb_integrator_schemas(json_t *schemas)
{
	static const struct { const char *name; const gb_fdesc *rows; const char *doc; } s[] = {
		{ GB_INT_SCHEMA_ERROR, rows_error, "The service picks the method for the "
		  "error asked (the default of simulate)." },
		{ GB_INT_SCHEMA_ADAPTIVE_EST, rows_adaptive_est, "An adaptive method and its "
		  "tolerances, with the global error estimate." },
		{ GB_INT_SCHEMA_FIXED_EST, rows_fixed_est, "A fixed-step method, with the "
		  "global error estimate." },
		{ GB_INT_SCHEMA_ADAPTIVE, rows_adaptive, "An adaptive method and its "
		  "tolerances." },
		{ GB_INT_SCHEMA_FIXED, rows_fixed, "A fixed-step method." },
	};
	size_t i;

	for (i = 0; i < sizeof s / sizeof s[0]; i++) {
		json_t *v = gb_desc_schema(s[i].rows, NULL, s[i].doc);

		if (v == NULL || json_object_set_new(schemas, s[i].name, v) != 0)
			return -1;
		/* rk4 is named; an adaptive tolerance without a method means dopri5 */
		if (s[i].rows == rows_fixed || s[i].rows == rows_fixed_est)
			json_object_set_new(v, "required", json_pack("[s]", "method"));
	}
	return 0;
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
