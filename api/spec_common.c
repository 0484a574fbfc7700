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

/* "model": the paper's values as defaults, then gb_model_check (422 invalid-physics). */
static int gb_spec_parse_model(const json_t *root, gb_model *m, gb_problem *p)
{
	gb_fctx c = { .root = root, .spec = m };
	const json_t *obj;
	gb_error err = {0};
	char ptr[sizeof err.field + 1];
	json_t *empty;
	int rc;

	if (gb_spec_object_or_empty(root, "model", &obj, &empty, p))
		return -1;
	rc = gb_desc_parse(gb_model_rows, obj, "/model", &c, p);
	json_decref(empty);
	if (rc)
		return -1;
	if (gb_model_check(m, &err) != GB_OK) {
		/* err.field is spec-relative ("model/J11", "model"): a pointer without the "/". */
		snprintf(ptr, sizeof ptr, "/%s", err.field[0] ? err.field : "model");
		return gb_problem_set(p, 422, "invalid-physics", NULL, ptr, "%s", err.msg);
	}
	return 0;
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

	(void)base;
	if (gb_spec_parse_model(root, m, p))
		return -1;
	c->model = m;
	c->T = gb_model_period(m);
	return 0;
}

static int gb_fc_model_canonical(const gb_fdesc *f, const void *spec, gb_strbuf *b)
{
	gb_desc_canonical(gb_model_rows, NULL, GB_FD_AT(spec, f->off, const gb_model), b);
	return 1;
}

static json_t *gb_fc_model_schema(const gb_fdesc *f)
{
	(void)f;
	return json_pack("{s:[{s:s}]}", "allOf", "$ref", "#/components/schemas/Model");
}

const gb_fcustom gb_fc_model = { gb_fc_model_parse, gb_fc_model_canonical,
				 gb_fc_model_schema };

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
	if (json_object_set_new(schemas, "Model", model) != 0)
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
