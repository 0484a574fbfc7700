/*
 * spec_common.c: the parts of a job spec that several kinds share: sub-objects, the
 * model (defaults the paper's, physics checked), the initial state (bounded, finite
 * right-hand side), and their canonical text.
 */
#include "api/internal.h"

#include <stdio.h>
#include <string.h>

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

int gb_spec_parse_model(const json_t *root, gb_model *m, gb_problem *p)
{
	const char *known[GB_MODEL_NFIELDS + 1];
	const json_t *obj;
	gb_error err = {0};
	char ptr[sizeof err.field + 1];
	int i;

	gb_model_init_paper(m);
	if (gb_spec_object(root, "", "model", &obj, p))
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

int gb_spec_parse_state(const json_t *root, const char *key, const gb_model *m, double x[3],
			gb_problem *p)
{
	const json_t *v = json_object_get(root, key);
	gb_error err = {0};
	char ptr[sizeof err.field + 1], base[64];
	size_t i;

	snprintf(base, sizeof base, "/%s", key);
	if (v != NULL) {
		if (!json_is_array(v))
			return gb_problem_set(p, 422, "invalid-type", NULL, base,
					      "%s must be an array of 3 numbers, not %s", base,
					      gb_json_type_name(v));
		if (json_array_size(v) != 3)
			return gb_problem_set(p, 422, "invalid-type", NULL, base,
					      "%s must hold exactly 3 numbers (alpha_dot, beta, "
					      "beta_dot), not %zu", base, json_array_size(v));
		for (i = 0; i < 3; i++) {
			gb_pointer_index(ptr, sizeof ptr, base, i);
			if (gb_field_number(json_array_get(v, i), ptr, &x[i], p))
				return -1;
		}
	}
	/* Bounded, with a finite right-hand side: refused now rather than failing later. */
	if (gb_model_check_state(m, x, key, &err) == GB_OK)
		return 0;
	snprintf(ptr, sizeof ptr, "/%s", err.field);
	return gb_problem_set(p, 422, "out-of-range", NULL, ptr, "%s", err.msg);
}

void gb_spec_canon_num(gb_strbuf *b, const char *sep, const char *key, double d)
{
	gb_strbuf_add(b, sep);
	gb_strbuf_add(b, "\"");
	gb_strbuf_add(b, key);
	gb_strbuf_add(b, "\":");
	gb_strbuf_add_double(b, d);
}

void gb_spec_canon_model(const gb_model *m, gb_strbuf *b)
{
	int order[GB_MODEL_NFIELDS], i, j, t;

	/* bytewise key order: J.. before eta, gamma, k1, k2 */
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
		gb_spec_canon_num(b, i ? "," : "", gb_model_field_names[order[i]],
				  *gb_model_field((gb_model *)m, order[i]));
	gb_strbuf_add(b, "}");
}

void gb_spec_canon_state(gb_strbuf *b, const char *sep, const char *key, const double x[3])
{
	int i;

	gb_strbuf_add(b, sep);
	gb_strbuf_add(b, "\"");
	gb_strbuf_add(b, key);
	gb_strbuf_add(b, "\":[");
	for (i = 0; i < 3; i++) {
		gb_strbuf_add(b, i ? "," : "");
		gb_strbuf_add_double(b, x[i]);
	}
	gb_strbuf_add(b, "]");
}
