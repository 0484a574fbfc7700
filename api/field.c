/*
 * field.c: reading one field of a spec with its JSON pointer. Jansson's json_unpack
 * reports errors without naming the field, so every spec is read field by field through
 * these helpers, and every error they report carries the RFC 6901 pointer of the value.
 */
#include "api/internal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

void gb_pointer_join(char *out, size_t out_size, const char *base, const char *key)
{
	size_t n = 0, k;
	const char *esc;

	for (k = 0; base[k] != '\0' && n + 1 < out_size; k++)
		out[n++] = base[k];
	if (n + 1 < out_size)
		out[n++] = '/';
	for (k = 0; key[k] != '\0'; k++) {
		esc = key[k] == '~' ? "~0" : key[k] == '/' ? "~1" : NULL;
		if (esc == NULL) {
			if (n + 1 >= out_size)
				break;
			out[n++] = key[k];
		} else {
			/* Never split an escape: a half escape would name another key. */
			if (n + 2 >= out_size)
				break;
			out[n++] = esc[0];
			out[n++] = esc[1];
		}
	}
	out[n] = '\0';
	gb_utf8_repair(out);
}

const char *gb_json_type_name(const json_t *v)
{
	switch (json_typeof(v)) {
	case JSON_OBJECT: return "an object";
	case JSON_ARRAY: return "an array";
	case JSON_STRING: return "a string";
	case JSON_INTEGER: case JSON_REAL: return "a number";
	case JSON_TRUE: case JSON_FALSE: return "a boolean";
	case JSON_NULL: return "null";
	}
	return "a value";
}

void gb_pointer_index(char *out, size_t out_size, const char *base, size_t i)
{
	snprintf(out, out_size, "%s/%zu", base, i);
}

int gb_field_check_keys(const json_t *obj, const char *base, const char *const known[],
			gb_problem *p)
{
	char ptr[sizeof p->pointer];
	const char *key;
	json_t *v;
	size_t i;

	/* json_object_foreach takes a non-const object but does not modify it. */
	json_object_foreach((json_t *)obj, key, v) {
		for (i = 0; known[i] != NULL; i++)
			if (strcmp(key, known[i]) == 0)
				break;
		if (known[i] != NULL)
			continue;
		gb_pointer_join(ptr, sizeof ptr, base, key);
		return gb_problem_set(p, 422, "unknown-field", NULL, ptr,
				      "unknown field \"%.200s\" in %s", key,
				      base[0] ? base : "the job spec");
	}
	return 0;
}

int gb_field_number(const json_t *v, const char *ptr, double *out, gb_problem *p)
{
	double d;

	if (!json_is_number(v))
		return gb_problem_set(p, 422, "invalid-type", NULL, ptr,
				      "%s must be a number, not %s", ptr,
				      gb_json_type_name(v));
	d = json_number_value(v);
	/* Jansson refuses NaN, Infinity and overflowing literals; this is the backstop. */
	if (!isfinite(d))
		return gb_problem_set(p, 422, "out-of-range", NULL, ptr,
				      "%s must be a finite number", ptr);
	*out = d;
	return 0;
}

