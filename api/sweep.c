/*
 * sweep.c: a sweep over one model parameter, shared by the bifurcation and lyapunov
 * kinds, and the shared integer/boolean/string fields of such specs.
 *
 *   "parameter": a model field (default "gamma"),
 *   "values": [v, ...]  or  "from", "to", "count"  (2 <= count <= 2001),
 *   "mode": "follow" (each value starts from the last state of the previous one: one
 *           attractor's branch) | "fixed" (each value starts from the same initial state)
 *
 * Canonical text always lists the values ("values":[...]), so that from/to/count and the
 * same explicit list are one job. Each value is checked with gb_model_check.
 */
#include "api/internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define GB_SWEEP_COUNT_MAX 2001

int gb_spec_int_opt(const json_t *obj, const char *base, const char *key, long dflt,
		    long lo, long hi, long *out, gb_problem *p)
{
	char ptr[96];
	double d;

	if (gb_field_number_opt(obj, base, key, (double)dflt, &d, NULL, p))
		return -1;
	snprintf(ptr, sizeof ptr, "%s/%s", base, key);
	if (d != floor(d))
		return gb_problem_set(p, 422, "invalid-type", NULL, ptr,
				      "%s = %.17g must be an integer", key, d);
	if (!(d >= (double)lo && d <= (double)hi))
		return gb_problem_set(p, 422, "out-of-range", NULL, ptr,
				      "%s = %.17g must be in [%ld, %ld]", key, d, lo, hi);
	*out = (long)d;
	return 0;
}

int gb_spec_bool_opt(const json_t *obj, const char *base, const char *key, int dflt,
		     int *out, gb_problem *p)
{
	const json_t *v = json_object_get(obj, key);
	char ptr[96];

	*out = dflt;
	if (v == NULL)
		return 0;
	if (!json_is_boolean(v)) {
		snprintf(ptr, sizeof ptr, "%s/%s", base, key);
		return gb_problem_set(p, 422, "invalid-type", NULL, ptr,
				      "%s must be true or false, not %s", ptr, gb_json_type_name(v));
	}
	*out = json_is_true(v);
	return 0;
}

int gb_spec_enum_opt(const json_t *obj, const char *base, const char *key,
		     const char *const names[], int dflt, int *out, gb_problem *p)
{
	const json_t *v = json_object_get(obj, key);
	char ptr[96], list[256] = "";
	size_t i, n = 0;

	*out = dflt;
	if (v == NULL)
		return 0;
	snprintf(ptr, sizeof ptr, "%s/%s", base, key);
	for (i = 0; names[i] != NULL && n < sizeof list; i++)
		n += (size_t)snprintf(list + n, sizeof list - n, "%s\"%s\"", i ? ", " : "",
				      names[i]);
	if (!json_is_string(v))
		return gb_problem_set(p, 422, "invalid-type", NULL, ptr,
				      "%s must be one of %s, not %s", ptr, list,
				      gb_json_type_name(v));
	for (i = 0; names[i] != NULL; i++)
		if (strcmp(json_string_value(v), names[i]) == 0) {
			*out = (int)i;
			return 0;
		}
	return gb_problem_set(p, 422, "out-of-range", NULL, ptr, "%s must be one of %s, not "
			      "\"%.60s\"", ptr, list, json_string_value(v));
}

static const char *const gb_sweep_modes[] = { "follow", "fixed", NULL };

/* Every value must give a valid body: checked here, with the value's pointer. */
static int gb_sweep_check_values(const gb_sweep *sw, const gb_model *base_model,
				 const char *base, gb_problem *p)
{
	size_t i;

	for (i = 0; i < sw->count; i++) {
		gb_model m = *base_model;
		gb_error err = {0};
		char ptr[96];

		if (!isfinite(sw->values[i]))
			return -1;
		*gb_model_field(&m, sw->parameter) = sw->values[i];
		if (gb_model_check(&m, &err) == GB_OK)
			continue;
		if (sw->listed) {
			char b2[80];

			snprintf(b2, sizeof b2, "%s/values", base);
			gb_pointer_index(ptr, sizeof ptr, b2, i);
		} else {
			snprintf(ptr, sizeof ptr, "%s/%s", base, i == 0 ? "from" : "to");
		}
		return gb_problem_set(p, 422, "invalid-physics", NULL, ptr,
				      "at %s = %.17g: %s", gb_model_field_names[sw->parameter],
				      sw->values[i], err.msg);
	}
	return 0;
}

int gb_sweep_parse(const json_t *obj, const char *base, const gb_model *m,
		   const gb_sweep_defaults *d, gb_sweep *sw, gb_problem *p)
{
	const json_t *pv = json_object_get(obj, "parameter"), *vals = json_object_get(obj, "values");
	char ptr[96];
	size_t i;
	int k;

	memset(sw, 0, sizeof *sw);
	sw->parameter = -1;
	if (pv == NULL) {
		for (k = 0; k < GB_MODEL_NFIELDS; k++)
			if (strcmp(gb_model_field_names[k], "gamma") == 0)
				sw->parameter = k;
	} else {
		snprintf(ptr, sizeof ptr, "%s/parameter", base);
		if (!json_is_string(pv))
			return gb_problem_set(p, 422, "invalid-type", NULL, ptr,
					      "%s must be a model field name", ptr);
		for (k = 0; k < GB_MODEL_NFIELDS; k++)
			if (strcmp(gb_model_field_names[k], json_string_value(pv)) == 0)
				sw->parameter = k;
		if (sw->parameter < 0)
			return gb_problem_set(p, 422, "out-of-range", NULL, ptr,
					      "unknown model field \"%.40s\" (J11 J12 J13 J22 J23 "
					      "J33 k1 k2 gamma eta)", json_string_value(pv));
	}
	if (gb_spec_enum_opt(obj, base, "mode", gb_sweep_modes, d->fixed ? 1 : 0, &k, p))
		return -1;
	sw->follow = k == 0;
	if (vals != NULL) {
		const char *other[] = { "from", "to", "count" };

		for (k = 0; k < 3; k++)
			if (json_object_get(obj, other[k]) != NULL) {
				snprintf(ptr, sizeof ptr, "%s/%s", base, other[k]);
				return gb_problem_set(p, 422, "unknown-field", NULL, ptr,
						      "%s does not apply with an explicit values "
						      "array (give one or the other)", other[k]);
			}
		snprintf(ptr, sizeof ptr, "%s/values", base);
		if (!json_is_array(vals) || json_array_size(vals) < 1 ||
		    json_array_size(vals) > GB_SWEEP_COUNT_MAX)
			return gb_problem_set(p, 422, json_is_array(vals) ? "out-of-range"
					      : "invalid-type", NULL, ptr,
					      "%s must be an array of 1 to %d numbers", ptr,
					      GB_SWEEP_COUNT_MAX);
		sw->count = json_array_size(vals);
		sw->listed = 1;
		sw->values = malloc(sw->count * sizeof *sw->values);
		if (sw->values == NULL)
			return gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		for (i = 0; i < sw->count; i++) {
			char ip[112];

			gb_pointer_index(ip, sizeof ip, ptr, i);
			if (gb_field_number(json_array_get(vals, i), ip, &sw->values[i], p))
				return -1;
		}
	} else {
		double from, to;
		long count;
		int has_from = json_object_get(obj, "from") != NULL;
		int has_to = json_object_get(obj, "to") != NULL;
		int is_gamma = strcmp(gb_model_field_names[sw->parameter], "gamma") == 0;

		if (!is_gamma && (!has_from || !has_to)) {
			snprintf(ptr, sizeof ptr, "%s/%s", base, has_from ? "to" : "from");
			return gb_problem_set(p, 422, "missing-field", NULL, ptr,
					      "a sweep over %s needs from and to (or values)",
					      gb_model_field_names[sw->parameter]);
		}
		if (gb_field_number_opt(obj, base, "from", d->from, &from, NULL, p) ||
		    gb_field_number_opt(obj, base, "to", d->to, &to, NULL, p) ||
		    gb_spec_int_opt(obj, base, "count", d->count, 1, GB_SWEEP_COUNT_MAX, &count, p))
			return -1;
		if (count == 1 && from != to) {
			snprintf(ptr, sizeof ptr, "%s/count", base);
			return gb_problem_set(p, 422, "out-of-range", NULL, ptr,
					      "count 1 needs from = to");
		}
		sw->count = (size_t)count;
		sw->values = malloc(sw->count * sizeof *sw->values);
		if (sw->values == NULL)
			return gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		for (i = 0; i < sw->count; i++)
			sw->values[i] = count == 1 ? from : (i + 1 == sw->count ? to :
				from + (to - from) * (double)i / (double)(count - 1));
	}
	return gb_sweep_check_values(sw, m, base, p);
}

void gb_sweep_clear(gb_sweep *sw)
{
	free(sw->values);
	sw->values = NULL;
}

void gb_sweep_canon_mode(const gb_sweep *sw, gb_strbuf *b, const char *sep)
{
	gb_strbuf_add(b, sep);
	gb_strbuf_add(b, "\"mode\":\"");
	gb_strbuf_add(b, sw->follow ? "follow" : "fixed");
	gb_strbuf_add(b, "\"");
}

void gb_sweep_canon_parameter(const gb_sweep *sw, gb_strbuf *b, const char *sep)
{
	gb_strbuf_add(b, sep);
	gb_strbuf_add(b, "\"parameter\":\"");
	gb_strbuf_add(b, gb_model_field_names[sw->parameter]);
	gb_strbuf_add(b, "\"");
}

void gb_sweep_canon_values(const gb_sweep *sw, gb_strbuf *b, const char *sep)
{
	size_t i;

	gb_strbuf_add(b, sep);
	gb_strbuf_add(b, "\"values\":[");
	for (i = 0; i < sw->count; i++) {
		gb_strbuf_add(b, i ? "," : "");
		gb_strbuf_add_double(b, sw->values[i]);
	}
	gb_strbuf_add(b, "]");
}
