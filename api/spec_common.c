/*
 * spec_common.c: the parts of a job spec that several kinds share: sub-objects, the
 * model (defaults the paper's, physics checked), the initial state (bounded, finite
 * right-hand side), and their canonical text.
 */
#include "api/desc.h"

#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "core/model.h"

int gb_spec_object_or_empty(const json_t *root, const char *key, const json_t **out,
			    json_t **empty, gb_problem *p)
{
	*empty = NULL;
	if (gb_spec_object(root, "", key, out, p))
		return -1;
	if (*out != NULL)
		return 0;
	*empty = json_object();
	if (*empty == NULL)
		return gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
	*out = *empty;
	return 0;
}

int gb_spec_object(const json_t *root, const char *base, const char *key,
		   const json_t **out, gb_problem *p)
{
	const json_t *v = json_object_get(root, key);
	char ptr[96];

	*out = v;
	if (v == NULL || json_is_object(v))
		return 0;
	snprintf(ptr, sizeof ptr, "%s/%s", base, key);
	return gb_problem_set(p, 422, "invalid-type", NULL, ptr,
			      "%s must be an object, not %s", ptr, gb_json_type_name(v));
}

/* ---- model.torque ------------------------------------------------------------------ */

/*
 * The torque m(tau) of MODEL.md on the beta axis: v = ... + J11 g sin x2 - k2 x3 - J11 m,
 * so a positive m acts against a positive gravity term J11 g sin x2. One object per type,
 * each described by its own table (offsets in a gb_torque; "type" is written as the
 * table's kind), bounds as the core's gb_torque_check and the work a job may do:
 *   constant  m = value                              for tau >= t_on
 *   periodic  m = amplitude sin(omega tau + phase)    for tau >= t_on (omega default eta)
 *   square    m = +-amplitude, frequency cycles per tau unit, + first, from t_on
 */
#define GB_TORQUE_KINDS "simulate, bifurcation, lyapunov, stability, ihb, basin and control" \
	/* take one */
#define GB_TORQUE_T_ON_MAX 1e7       /* the longest run of any kind */
#define GB_TORQUE_FREQUENCY_MAX 1e4  /* 2e4 switches per tau unit: every one is a stop */

static double gb_torque_omega_default(const gb_fdesc *f, const gb_fctx *c)
{
	(void)f;
	return c->model->eta;
}

#define GB_TQ(m) offsetof(gb_torque, m)
#define GB_TQ_TYPE { .name = "type", .type = GB_F_KIND, .doc = "The torque's law." }
#define GB_TQ_T_ON \
	{ .name = "t_on", .type = GB_F_NUMBER, .off = GB_TQ(t_on), \
	  .flags = GB_FD_MIN | GB_FD_MAX | GB_FD_TIME, .lo = 0, .hi = GB_TORQUE_T_ON_MAX, \
	  .dflt = 0, .doc = "Switch-on time in tau units, or {\"periods\": n} for n T (m = 0 " \
	  "before it)." }
#define GB_TQ_AMPLITUDE(name_, doc_) \
	{ .name = name_, .type = GB_F_NUMBER, .off = GB_TQ(amplitude), \
	  .flags = GB_FD_REQUIRED | GB_FD_MIN | GB_FD_MAX, .lo = -GB_MODEL_VALUE_MAX, \
	  .hi = GB_MODEL_VALUE_MAX, .doc = doc_ }

static const gb_fdesc gb_torque_constant_rows[] = {
	GB_TQ_TYPE,
	GB_TQ_AMPLITUDE("value", "m = value (the paper's gamma2 of section 8)."),
	GB_TQ_T_ON,
	{ .name = NULL }
};

static const gb_fdesc gb_torque_periodic_rows[] = {
	GB_TQ_TYPE,
	GB_TQ_AMPLITUDE("amplitude", "A of m = A sin(omega tau + phase) (section 9's gamma2)."),
	{ .name = "omega", .type = GB_F_NUMBER, .off = GB_TQ(omega),
	  .flags = GB_FD_MIN | GB_FD_MAX, .lo = 0, .hi = GB_MODEL_VALUE_MAX,
	  .dflt_rule = gb_torque_omega_default, .dflt_doc = "eta (the forcing frequency)",
	  .doc = "Angular frequency (the paper's Omega), per tau unit." },
	{ .name = "phase", .type = GB_F_NUMBER, .off = GB_TQ(phase),
	  .flags = GB_FD_MIN | GB_FD_MAX, .lo = -GB_MODEL_VALUE_MAX, .hi = GB_MODEL_VALUE_MAX,
	  .dflt = 0, .doc = "Phase in radians, of absolute time tau (not of tau - t_on)." },
	GB_TQ_T_ON,
	{ .name = NULL }
};

static const gb_fdesc gb_torque_square_rows[] = {
	GB_TQ_TYPE,
	GB_TQ_AMPLITUDE("amplitude", "m = +amplitude on the first half period from t_on, "
			"then -amplitude, alternating (section 10's dither as a torque)."),
	{ .name = "frequency", .type = GB_F_NUMBER, .off = GB_TQ(frequency),
	  .flags = GB_FD_REQUIRED | GB_FD_MIN | GB_FD_MIN_OPEN | GB_FD_MAX, .lo = 0,
	  .hi = GB_TORQUE_FREQUENCY_MAX, .doc = "Cycles per tau unit (two switches each; "
	  "the integrator stops on every switch, at most 2e7 of them over a job's runs: "
	  "422 here beyond)." },
	GB_TQ_T_ON,
	{ .name = NULL }
};

/* The types in gb_torque_kind order from GB_TORQUE_CONSTANT on. */
static const struct {
	const char *name;
	gb_torque_kind kind;
	const gb_fdesc *rows;
	const char *schema;   /* components.schemas name */
	const char *doc;
} gb_torque_types[] = {
	{ "constant", GB_TORQUE_CONSTANT, gb_torque_constant_rows, "TorqueConstant",
	  "A constant torque m = value from t_on on." },
	{ "periodic", GB_TORQUE_PERIODIC, gb_torque_periodic_rows, "TorquePeriodic",
	  "A periodic torque m = amplitude sin(omega tau + phase) from t_on on." },
	{ "square", GB_TORQUE_SQUARE, gb_torque_square_rows, "TorqueSquare",
	  "A square-wave torque m = +-amplitude, frequency cycles per tau unit, from t_on on "
	  "(starting with +amplitude)." },
};
#define GB_TORQUE_NTYPES (sizeof gb_torque_types / sizeof gb_torque_types[0])

/*
 * model.torque (v: the member, or NULL) into *q: the type first (required: it picks the
 * table), then its table, then gb_torque_check. model: the parsed, checked model.
 */
static int gb_torque_parse(const json_t *v, const gb_model *model, gb_torque *q,
			   gb_problem *p)
{
	const char *base = "/model/torque", *type;
	const json_t *t;
	gb_fctx c = { .spec = q, .model = model, .T = gb_model_period(model) };
	gb_error err = { 0 };
	char ptr[sizeof err.field + 8];
	size_t i;

	memset(q, 0, sizeof *q);
	if (v == NULL)
		return 0;
	c.root = v;
	if (!json_is_object(v))
		return gb_problem_set(p, 422, "invalid-type", NULL, base,
				      "%s must be an object, not %s", base, gb_json_type_name(v));
	t = json_object_get(v, "type");
	if (t == NULL)
		return gb_problem_set(p, 422, "missing-field", NULL, "/model/torque/type",
				      "/model/torque/type is required: \"constant\", "
				      "\"periodic\" or \"square\"");
	type = json_string_value(t);
	for (i = 0; type != NULL && i < GB_TORQUE_NTYPES; i++)
		if (strcmp(type, gb_torque_types[i].name) == 0)
			break;
	if (type == NULL || i == GB_TORQUE_NTYPES)
		return gb_problem_set(p, 422, type == NULL ? "invalid-type" : "out-of-range",
				      NULL, "/model/torque/type", "/model/torque/type must be "
				      "one of \"constant\", \"periodic\", \"square\", not %s%.60s%s",
				      type ? "\"" : "", type ? type : gb_json_type_name(t),
				      type ? "\"" : "");
	q->kind = gb_torque_types[i].kind;
	if (gb_desc_parse(gb_torque_types[i].rows, v, base, &c, p))
		return -1;
	if (gb_torque_check(q, &err) != GB_OK) {
		/* err.field is "torque/<name>" */
		snprintf(ptr, sizeof ptr, "/model/%s", err.field[0] ? err.field : "torque");
		return gb_problem_set(p, 422, "out-of-range", NULL, ptr, "%s", err.msg);
	}
	return 0;
}

int gb_torque_check_work(const gb_torque *q, double horizon, double runs, const char *what,
			 gb_problem *p)
{
	double span = horizon - q->t_on, stops;

	if (q->kind != GB_TORQUE_SQUARE || !(span > 0))
		return 0;
	stops = 2.0 * q->frequency * span * runs;
	if (stops <= GB_TORQUE_STOPS_MAX)
		return 0;
	return gb_problem_set(p, 422, "out-of-range", NULL, "/model/torque/frequency",
			      "a square torque of frequency %.17g switches %.3g times over %s "
			      "(%.17g tau after t_on, x %.17g), each switch a stop of the "
			      "integrator, more than the %g one job may make: give a frequency "
			      "<= %.4g, a later t_on or a shorter run", q->frequency, stops, what,
			      span, runs, GB_TORQUE_STOPS_MAX,
			      GB_TORQUE_STOPS_MAX / (2.0 * span * runs));
}

/* The canonical text of q (not GB_TORQUE_NONE): its table's, "type" as the kind. */
static void gb_torque_canonical(const gb_torque *q, gb_strbuf *b)
{
	size_t i;

	for (i = 0; i < GB_TORQUE_NTYPES; i++)
		if (gb_torque_types[i].kind == q->kind)
			gb_desc_canonical(gb_torque_types[i].rows, gb_torque_types[i].name, q, b);
}

/*
 * "model": the paper's values as defaults, then gb_model_check (422 invalid-physics),
 * then its torque (into *q; q NULL: the kind takes none, and a torque given is refused
 * naming the kind, kind).
 */
static int gb_spec_parse_model(const json_t *root, gb_model *m, gb_torque *q,
			       const char *kind, gb_problem *p)
{
	gb_fctx c = { .root = root, .spec = m };
	const json_t *obj, *tq;
	gb_error err = {0};
	char ptr[sizeof err.field + 1];
	json_t *empty, *rest = NULL;
	int rc;

	if (gb_spec_object_or_empty(root, "model", &obj, &empty, p))
		return -1;
	tq = json_object_get(obj, "torque");
	if (tq != NULL && q == NULL) {
		json_decref(empty);
		return gb_problem_set(p, 422, "invalid-combination", NULL, "/model/torque",
				      "the %s kind does not take model.torque: the kinds "
				      "that do are " GB_TORQUE_KINDS, kind);
	}
	if (tq != NULL) {   /* the numbers by their table, the torque apart */
		rest = json_copy((json_t *)obj);
		if (rest == NULL || json_object_del(rest, "torque") != 0) {
			json_decref(rest);
			return gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		}
		obj = rest;
	}
	rc = gb_desc_parse(gb_model_rows, obj, "/model", &c, p);
	json_decref(empty);
	json_decref(rest);
	if (rc)
		return -1;
	if (gb_model_check(m, &err) != GB_OK) {
		/* err.field is spec-relative ("model/J11", "model"): a pointer without the "/". */
		snprintf(ptr, sizeof ptr, "/%s", err.field[0] ? err.field : "model");
		return gb_problem_set(p, 422, "invalid-physics", NULL, ptr, "%s", err.msg);
	}
	return q != NULL ? gb_torque_parse(tq, m, q, p) : 0;
}

/* ---- the model and the state, described ------------------------------------------ */

#define GB_MODEL_ROW(field, flags_, lo_, doc_, form_) \
	{ .name = #field, .type = GB_F_NUMBER, .off = offsetof(gb_model, field), \
	  .flags = (flags_) | GB_FD_MIN | GB_FD_MAX | GB_FD_CORE_BOUNDS, .lo = (lo_), \
	  .hi = GB_MODEL_VALUE_MAX, .dflt_rule = gb_model_paper, \
	  .doc = (doc_), .form = (form_) }

/* The paper's value of a model field (gb_model_init_paper: the core's defaults). */
static double gb_model_paper(const gb_fdesc *f, const gb_fctx *c)
{
	gb_model m;

	(void)c;
	gb_model_init_paper(&m);
	return *GB_FD_AT(&m, f->off, double);
}

/* The fields of "model", relative to a gb_model; bounds as gb_model_check has them. */
const gb_fdesc gb_model_rows[] = {
	GB_MODEL_ROW(gamma, 0, -GB_MODEL_VALUE_MAX, "Amplitude of the support's vibrating acceleration, in g0.",
		     "{\"hint\":\"vibration amplitude\"}"),
	GB_MODEL_ROW(eta, GB_FD_MIN_OPEN, 0, "Forcing frequency omega / omega_n; "
		     "the forcing period is T = 2 pi / eta.", "{\"hint\":\"forcing frequency\"}"),
	GB_MODEL_ROW(k1, 0, 0, "Damping of the alpha axis (k1 / omega_n).", NULL),
	GB_MODEL_ROW(k2, 0, 0, "Damping of the beta axis (k2 / omega_n).", NULL),
	GB_MODEL_ROW(J11, GB_FD_MIN_OPEN, 0,
		     "Axial moment of inertia about the beta (x1 body) axis, scaled.",
		     "{\"more\":true}"),
	GB_MODEL_ROW(J12, 0, -GB_MODEL_VALUE_MAX, "Product of inertia x1 x2 (enters [J] with a minus sign).",
		     "{\"more\":true}"),
	GB_MODEL_ROW(J13, 0, -GB_MODEL_VALUE_MAX, "Product of inertia x1 x3.", "{\"more\":true}"),
	GB_MODEL_ROW(J22, GB_FD_MIN_OPEN, 0, "Axial moment of inertia, x2 body axis.",
		     "{\"more\":true}"),
	GB_MODEL_ROW(J23, 0, -GB_MODEL_VALUE_MAX, "Product of inertia x2 x3.", "{\"more\":true}"),
	GB_MODEL_ROW(J33, GB_FD_MIN_OPEN, 0, "Axial moment of inertia, x3 body axis.",
		     "{\"more\":true}"),
	{ .name = NULL }
};

static int gb_fc_model_parse(const json_t *root, const char *base, const gb_fdesc *f,
			     gb_fctx *c, gb_problem *p)
{
	gb_model *m = GB_FD_AT(c->spec, f->off, gb_model);
	const gb_model_arg *a = f->arg;
	const char *kind = json_string_value(json_object_get(root, "kind"));
	gb_torque *q = a ? GB_FD_AT(c->spec, a->torque_off, gb_torque) : NULL;

	(void)base;
	if (gb_spec_parse_model(root, m, q, kind ? kind : "given", p))
		return -1;
	c->model = m;
	c->torque = q;
	c->T = gb_model_period(m);
	return 0;
}

/* The model's members, then "torque" when there is one (it sorts after them all). */
static int gb_fc_model_canonical(const gb_fdesc *f, const void *spec, gb_strbuf *b)
{
	const gb_model_arg *a = f->arg;
	const gb_torque *q = a ? GB_FD_AT(spec, a->torque_off, const gb_torque) : NULL;
	gb_strbuf tmp;

	if (q == NULL || q->kind == GB_TORQUE_NONE) {
		gb_desc_canonical(gb_model_rows, NULL, GB_FD_AT(spec, f->off, const gb_model), b);
		return 1;
	}
	gb_strbuf_init(&tmp);
	gb_desc_canonical(gb_model_rows, NULL, GB_FD_AT(spec, f->off, const gb_model), &tmp);
	if (tmp.failed || tmp.len < 2) {
		b->failed = 1;
		gb_strbuf_clear(&tmp);
		return 1;
	}
	tmp.s[tmp.len - 1] = '\0';     /* drop the closing brace */
	gb_strbuf_add(b, tmp.s);
	gb_strbuf_clear(&tmp);
	gb_strbuf_add(b, ",\"torque\":");
	gb_torque_canonical(q, b);
	gb_strbuf_add(b, "}");
	return 1;
}

static json_t *gb_fc_model_schema(const gb_fdesc *f)
{
	(void)f;
	return json_pack("{s:[{s:s}]}", "allOf", "$ref", "#/components/schemas/Model");
}

const gb_fcustom gb_fc_model = { gb_fc_model_parse, gb_fc_model_canonical,
				 gb_fc_model_schema };

#define GB_TORQUE_DOC "An open-loop torque m(tau) on the beta axis (MODEL.md's m): it " \
	"enters the beta equation as v = 1/2 Z x1^2 + J11 g(tau) sin x2 - k2 x3 - J11 m(tau), " \
	"so a positive m acts against a positive gravity term J11 g sin x2 (it drives beta_dot " \
	"negative). Absent: no torque. Taken by " GB_TORQUE_KINDS " (in a control job it " \
	"is part of the model in both runs, added to a torque strategy's)."

/* Torque: a oneOf of the three types by "type", each its table's schema. */
static int gb_torque_schemas(json_t *schemas)
{
	json_t *one = json_array(), *map = json_object(), *s;
	char ref[96];
	size_t i;

	if (one == NULL || map == NULL)
		goto fail;
	for (i = 0; i < GB_TORQUE_NTYPES; i++) {
		s = gb_desc_schema(gb_torque_types[i].rows, gb_torque_types[i].name,
				   gb_torque_types[i].doc);
		if (s == NULL || json_object_set_new(schemas, gb_torque_types[i].schema, s) != 0)
			goto fail;
		snprintf(ref, sizeof ref, "#/components/schemas/%s", gb_torque_types[i].schema);
		json_array_append_new(one, json_pack("{s:s}", "$ref", ref));
		json_object_set_new(map, gb_torque_types[i].name, json_string(ref));
	}
	s = json_pack("{s:o,s:{s:s,s:o},s:s}", "oneOf", one, "discriminator", "propertyName",
		      "type", "mapping", map, "description", GB_TORQUE_DOC);
	return s == NULL || json_object_set_new(schemas, "Torque", s) != 0 ? -1 : 0;
fail:
	json_decref(one);
	json_decref(map);
	return -1;
}

int gb_desc_shared_schemas(json_t *schemas)
{
	json_t *model = gb_desc_schema(gb_model_rows, NULL, "Parameters of the model; omitted "
				       "fields take the paper's values. The inertia tensor "
				       "[[J11,-J12,-J13],[-J12,J22,-J23],[-J13,-J23,J33]] must be "
				       "positive definite with principal moments obeying the "
				       "triangle inequality, and A(beta) = J11 K(beta) - B(beta)^2 "
				       "> 0 for every beta (else 422 invalid-physics).");
	json_t *props = json_object_get(model, "properties"), *v;
	char doc[256];
	gb_model m;
	int i;

	if (model == NULL)
		return -1;
	/* the paper's values are constants: give them as the defaults */
	gb_model_init_paper(&m);
	for (i = 0; gb_model_rows[i].name != NULL; i++) {
		v = json_object_get(props, gb_model_rows[i].name);
		json_object_set_new(v, "default",
				    json_real(*GB_FD_AT(&m, gb_model_rows[i].off, double)));
	}
	json_object_set_new(model, "x-gimbal-form", json_pack("{s:s}", "label", "Model"));
	if (json_object_set_new(schemas, "Periods", json_pack(
		"{s:s,s:[s],s:b,s:{s:{s:s,s:i}},s:s}", "type", "object", "required", "periods",
		"additionalProperties", 0, "properties", "periods", "type", "number", "minimum", 0,
		"description", "A time in forcing periods: {\"periods\": n} is n T, T = 2 pi / "
		"eta of the spec's model, in every field that takes a time in tau. The service "
		"stores the tau value, so both forms are one canonical spec and one job id.")) != 0)
		return -1;
	if (gb_torque_schemas(schemas) != 0 ||
	    json_object_set_new(props, "torque", json_pack("{s:[{s:s}],s:s,s:{s:s,s:b,s:b}}",
							    "allOf", "$ref",
							    "#/components/schemas/Torque",
							    "description", GB_TORQUE_DOC,
							    "x-gimbal-form", "label", "Torque m(tau)",
							    "toggle", 1, "more", 1)) != 0 ||
	    json_object_set_new(schemas, "Model", model) != 0)
		return -1;
	snprintf(doc, sizeof doc, "(alpha_dot, beta, beta_dot) at tau = 0: |alpha_dot|, "
		 "|beta_dot| <= %g, |beta| <= %g, with a finite right-hand side there.",
		 GB_MODEL_VALUE_MAX, GB_MODEL_BETA_MAX);
	v = json_pack("{s:s,s:i,s:i,s:{s:s},s:s}", "type", "array", "minItems", 3, "maxItems", 3,
		      "items", "type", "number", "description", doc);
	json_object_set_new(v, "x-gimbal-form", json_pack("{s:s}", "hint", "(alpha_dot, beta, "
							  "beta_dot)"));
	if (v == NULL || json_object_set_new(schemas, "State", v) != 0)
		return -1;
	return gb_integrator_schemas(schemas);
}
