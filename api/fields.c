/*
 * fields.c: a kind's fields as a Markdown table (`gimbal fields KIND`), made from the
 * same schemas the OpenAPI document serves, so the documentation of a field is its
 * description (desc.h) and nothing written by hand.
 */
#include "api/desc.h"

#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The schema a property points to ($ref, or an allOf of one $ref), or the property. */
static const json_t *gb_fl_target(const json_t *schemas, const json_t *s)
{
	const json_t *ref = json_object_get(s, "$ref"), *all = json_object_get(s, "allOf");

	if (ref == NULL && json_array_size(all) == 1)
		ref = json_object_get(json_array_get(all, 0), "$ref");
	if (json_is_string(ref)) {
		const char *r = json_string_value(ref), *name = strrchr(r, '/');

		if (name != NULL && json_object_get(schemas, name + 1) != NULL)
			return json_object_get(schemas, name + 1);
	}
	return s;
}

/* A number of the schema in shortest form. */
static void gb_fl_num(FILE *f, const json_t *v)
{
	char num[32];

	if (json_is_integer(v))
		fprintf(f, "%lld", (long long)json_integer_value(v));
	else if (gb_canon_double(num, sizeof num, json_number_value(v)) > 0)
		fputs(num, f);
}

static void gb_fl_type(FILE *f, const json_t *s, const json_t *target)
{
	const json_t *e = json_object_get(target, "enum"), *v;
	const char *type = json_string_value(json_object_get(target, "type"));
	size_t i;

	if (json_is_array(e)) {
		json_array_foreach(e, i, v)
			fprintf(f, "%s`\"%s\"`", i ? " \\| " : "", json_string_value(v));
	} else if (type != NULL && strcmp(type, "array") == 0 &&
		   json_integer_value(json_object_get(target, "minItems")) == 3 &&
		   json_integer_value(json_object_get(target, "maxItems")) == 3) {
		fputs("state `[x1, x2, x3]`", f);
	} else if (type != NULL && strcmp(type, "array") == 0) {
		fputs("array of numbers", f);
	} else {
		fputs(type ? type : "object", f);
	}
}

static void gb_fl_range(FILE *f, const json_t *s)
{
	const json_t *lo = json_object_get(s, "minimum"), *hi = json_object_get(s, "maximum");

	if (lo && hi) {
		fputs(json_is_true(json_object_get(s, "exclusiveMinimum")) ? "(" : "[", f);
		gb_fl_num(f, lo);
		fputs(", ", f);
		gb_fl_num(f, hi);
		fputs(json_is_true(json_object_get(s, "exclusiveMaximum")) ? ")" : "]", f);
	} else if (lo) {
		fputs(json_is_true(json_object_get(s, "exclusiveMinimum")) ? "> " : ">= ", f);
		gb_fl_num(f, lo);
	} else if (hi) {
		fputs(json_is_true(json_object_get(s, "exclusiveMaximum")) ? "< " : "<= ", f);
		gb_fl_num(f, hi);
	}
}

/* The default: the schema's constant, or the rule the description ends with. */
static void gb_fl_default(FILE *f, const json_t *s, const char *doc)
{
	const json_t *d = json_object_get(s, "default");
	const char *rule = doc ? strstr(doc, "Default: ") : NULL;
	size_t i;
	json_t *v;

	if (json_is_array(d)) {
		fputs("`[", f);
		json_array_foreach(d, i, v) {
			fputs(i ? ", " : "", f);
			gb_fl_num(f, v);
		}
		fputs("]`", f);
	} else if (json_is_number(d)) {
		fputs("`", f);
		gb_fl_num(f, d);
		fputs("`", f);
	} else if (json_is_string(d)) {
		fprintf(f, "`\"%s\"`", json_string_value(d));
	} else if (json_is_boolean(d)) {
		fputs(json_is_true(d) ? "`true`" : "`false`", f);
	} else if (rule != NULL) {
		fprintf(f, "%.*s", (int)strcspn(rule + 9, "."), rule + 9);
	}
}

static void gb_fl_props(FILE *f, const json_t *schemas, const json_t *obj, const char *base,
			const char *family);

static void gb_fl_prop(FILE *f, const json_t *schemas, const char *ptr, const json_t *s,
		       const char *family)
{
	const json_t *t = gb_fl_target(schemas, s), *any = json_object_get(s, "anyOf"), *alt;
	const json_t *one = json_object_get(s, "oneOf");
	const char *doc = json_string_value(json_object_get(s, "description"));
	const char *tdoc = json_string_value(json_object_get(t, "description"));
	size_t i;

	if (json_is_array(any)) {       /* the integrator's families, each with its fields */
		fprintf(f, "| `%s` | object | | | %s |\n", ptr, doc ? doc : "");
		json_array_foreach(any, i, alt) {
			const char *r = json_string_value(json_object_get(alt, "$ref"));

			gb_fl_props(f, schemas, gb_fl_target(schemas, alt), ptr,
				    r && strrchr(r, '/') ? strrchr(r, '/') + 1 : NULL);
		}
		return;
	}
	if (json_is_array(one) && json_object_get(s, "discriminator") != NULL) {
		/* a control strategy: each type's fields, the type named */
		fprintf(f, "| `%s` | object | | | %s |\n", ptr, doc ? doc : "");
		json_array_foreach(one, i, alt) {
			const json_t *ty = json_object_get(json_object_get(alt, "properties"), "type");

			gb_fl_props(f, schemas, alt, ptr,
				    json_string_value(json_array_get(json_object_get(ty, "enum"), 0)));
		}
		return;
	}
	if (json_is_array(one) && json_object_get(s, "discriminator") == NULL &&
	    json_is_string(json_object_get(json_array_get(one, 0), "type"))) {
		/* a time (GB_FD_TIME): tau as the first alternative, or {"periods": n} */
		const json_t *num = json_array_get(one, 0);

		fprintf(f, "| `%s` | ", ptr);
		gb_fl_type(f, num, num);
		fputs(" or `{\"periods\": n}`", f);
		fputs(" | ", f);
		gb_fl_default(f, num, doc);
		fputs(" | ", f);
		gb_fl_range(f, num);
		fprintf(f, " | %s%s%s", family ? "(" : "", family ? family : "", family ? ") " : "");
		if (doc != NULL) {
			const char *rule = strstr(doc, " Default: ");

			fprintf(f, "%.*s", rule ? (int)(rule - doc) : (int)strlen(doc), doc);
		}
		fputs(" |\n", f);
		return;
	}
	if (json_object_get(t, "properties") != NULL && t != json_object_get(schemas, "State")) {
		if (json_object_get(s, "description") || json_object_get(t, "description"))
			fprintf(f, "| `%s` | object | | | %s |\n", ptr, doc ? doc : tdoc);
		gb_fl_props(f, schemas, t, ptr, NULL);
		return;
	}
	if (!doc)
		doc = tdoc;
	fprintf(f, "| `%s` | ", ptr);
	gb_fl_type(f, s, t);
	fputs(" | ", f);
	gb_fl_default(f, json_object_get(s, "default") ? s : t, doc);
	fputs(" | ", f);
	gb_fl_range(f, t);
	fputs(" | ", f);
	if (family != NULL)
		fprintf(f, "(%s) ", family);
	if (doc != NULL) {
		const char *rule = strstr(doc, " Default: ");

		fprintf(f, "%.*s", rule ? (int)(rule - doc) : (int)strlen(doc), doc);
	}
	fputs(" |\n", f);
}

static void gb_fl_props(FILE *f, const json_t *schemas, const json_t *obj, const char *base,
			const char *family)
{
	const json_t *props = json_object_get(obj, "properties"), *v;
	const char *key;
	char ptr[256];

	json_object_foreach((json_t *)props, key, v) {
		if (strcmp(key, "kind") == 0 && base[0] == '\0')
			continue;
		gb_pointer_join(ptr, sizeof ptr, base, key);
		gb_fl_prop(f, schemas, ptr, v, family);
	}
}

char *gb_fields_markdown(const char *kind)
{
	json_t *schemas = json_object();
	gb_problem p = { 0 };
	const json_t *spec;
	char name[64], *text = NULL;
	size_t len = 0;
	FILE *f;

	snprintf(name, sizeof name, "%sSpec", kind);
	name[0] = (char)toupper((unsigned char)name[0]);
	if (schemas == NULL || gb_openapi_spec_schemas(schemas, &p) ||
	    (spec = json_object_get(schemas, name)) == NULL) {
		json_decref(schemas);
		return NULL;
	}
	f = open_memstream(&text, &len);
	if (f != NULL) {
		fprintf(f, "### %s\n\n%s\n\n", kind,
			json_string_value(json_object_get(spec, "description")));
		fputs("| field | type | default | range | meaning |\n| --- | --- | --- | --- | --- |\n",
		      f);
		gb_fl_props(f, schemas, spec, "", NULL);
		if (fclose(f) != 0) {
			free(text);
			text = NULL;
		}
	}
	json_decref(schemas);
	return text;
}
