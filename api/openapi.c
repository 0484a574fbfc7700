/*
 * openapi.c: the served OpenAPI document, put together at build time (server/tools/
 * openapi_gen.c) from three parts:
 *
 *   base       server/openapi.json: paths, responses, the status, problem, list and
 *              result schemas (hand-written, checked by validators in CI)
 *   specs      the spec schemas of every kind (components.schemas.<Kind>Spec, Model,
 *              State, the integrators, JobSpec), from the field descriptions of api/
 *              (desc.h), never written by hand
 *   examples   server/openapi_examples.json: {"<kind>": {"summary", "spec", "result"}}
 *              taken from real runs (tests/contract/make_examples.py), placed as the
 *              request body's and the result response's examples and as the examples
 *              of the kind's spec and result schemas
 *
 * A name in specs replaces the same name in base, so the description is the only source
 * of a spec's schema.
 */
#include "api/internal.h"

#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* "simulate" -> "SimulateSpec" (suffix "Spec") or "SimulateResult". */
static void gb_oa_schema_name(char *buf, size_t size, const char *kind, const char *suffix)
{
	snprintf(buf, size, "%s%s", kind, suffix);
	if (buf[0] != '\0')
		buf[0] = (char)toupper((unsigned char)buf[0]);
}

/* obj at the path of keys (NULL-terminated), created as objects where missing. */
static json_t *gb_oa_path(json_t *obj, const char *const keys[])
{
	size_t i;

	for (i = 0; obj != NULL && keys[i] != NULL; i++) {
		json_t *next = json_object_get(obj, keys[i]);

		if (next == NULL) {
			next = json_object();
			if (next == NULL || json_object_set_new(obj, keys[i], next) != 0)
				return NULL;
		}
		obj = json_is_object(next) ? next : NULL;
	}
	return obj;
}

static int gb_oa_fail(gb_problem *p, const char *what)
{
	gb_problem_set(p, 500, "openapi", "OpenAPI document", "", "%s", what);
	return -1;
}

/*
 * Write v as indented JSON with reals in their shortest form (gb_canon_double: 0.1, not
 * json_dumps's 0.10000000000000001); strings and key order as Jansson keeps them.
 */
static void gb_oa_write(FILE *f, const json_t *v, int depth)
{
	const char *key;
	json_t *item;
	size_t i, n = 0;
	char num[32], *s;

	switch (json_typeof(v)) {
	case JSON_OBJECT:
		if (json_object_size(v) == 0) {
			fputs("{}", f);
			break;
		}
		fputs("{", f);
		json_object_foreach((json_t *)v, key, item) {
			json_t *k = json_string(key);

			s = k ? json_dumps(k, JSON_ENCODE_ANY | JSON_ENSURE_ASCII) : NULL;
			fprintf(f, "%s\n%*s%s: ", n++ ? "," : "", 2 * (depth + 1), "", s ? s : "\"\"");
			free(s);
			json_decref(k);
			gb_oa_write(f, item, depth + 1);
		}
		fprintf(f, "\n%*s}", 2 * depth, "");
		break;
	case JSON_ARRAY:
		if (json_array_size(v) == 0) {
			fputs("[]", f);
			break;
		}
		fputs("[", f);
		json_array_foreach(v, i, item) {
			fprintf(f, "%s\n%*s", i ? "," : "", 2 * (depth + 1), "");
			gb_oa_write(f, item, depth + 1);
		}
		fprintf(f, "\n%*s]", 2 * depth, "");
		break;
	case JSON_REAL:
		if (gb_canon_double(num, sizeof num, json_real_value(v)) < 0)
			fputs("null", f);
		else
			fputs(num, f);
		break;
	default:
		s = json_dumps(v, JSON_ENCODE_ANY | JSON_ENSURE_ASCII);
		fputs(s ? s : "null", f);
		free(s);
	}
}

/* The document as text (malloc'd, final newline), NULL on ENOMEM. */
static char *gb_oa_dump(const json_t *doc, size_t *len)
{
	char *text = NULL;
	FILE *f = open_memstream(&text, len);

	if (f == NULL)
		return NULL;
	gb_oa_write(f, doc, 0);
	fputc('\n', f);
	if (fclose(f) != 0) {
		free(text);
		return NULL;
	}
	return text;
}

/* One kind's example into the document. */
static int gb_oa_example(json_t *doc, const char *kind, json_t *ex, gb_problem *p)
{
	static const char *const post[] = { "paths", "/v1/jobs", "post", "requestBody",
					    "content", "application/json", "examples", NULL };
	static const char *const res[] = { "paths", "/v1/jobs/{id}/result", "get", "responses",
					   "200", "content", "application/json", "examples",
					   NULL };
	static const char *const schemas[] = { "components", "schemas", NULL };
	json_t *spec = json_object_get(ex, "spec"), *result = json_object_get(ex, "result");
	json_t *summary = json_object_get(ex, "summary"), *at, *sch;
	char name[64];

	if (!json_is_object(spec) || !json_is_object(result))
		return gb_oa_fail(p, "an example needs a spec and a result object");
	at = gb_oa_path(doc, post);
	if (at == NULL)
		return gb_oa_fail(p, "no request body to hold the examples");
	json_object_del(json_object_get(json_object_get(json_object_get(json_object_get(
		json_object_get(json_object_get(doc, "paths"), "/v1/jobs"), "post"),
		"requestBody"), "content"), "application/json"), "example");
	if (json_object_set_new(at, kind, json_pack("{s:O?,s:O}", "summary", summary,
						      "value", spec)) != 0)
		return gb_oa_fail(p, "out of memory");
	at = gb_oa_path(doc, res);
	if (at == NULL || json_object_set_new(at, kind, json_pack("{s:O?,s:O}", "summary",
								 summary, "value", result)) != 0)
		return gb_oa_fail(p, "no result response to hold the examples");
	sch = gb_oa_path(doc, schemas);
	gb_oa_schema_name(name, sizeof name, kind, "Spec");
	if (json_is_object(json_object_get(sch, name)))
		json_object_set(json_object_get(sch, name), "example", spec);
	gb_oa_schema_name(name, sizeof name, kind, "Result");
	if (json_is_object(json_object_get(sch, name)))
		json_object_set(json_object_get(sch, name), "example", result);
	return 0;
}

int gb_openapi_document(const char *base, size_t base_len, const char *examples,
			size_t examples_len, char **out, size_t *out_len, gb_problem *p)
{
	static const char *const schemas_path[] = { "components", "schemas", NULL };
	json_t *doc = NULL, *ex = NULL, *schemas, *v;
	json_error_t jerr;
	const char *key;
	char *text;
	int rc = -1;

	*out = NULL;
	doc = json_loadb(base, base_len, JSON_REJECT_DUPLICATES, &jerr);
	if (!json_is_object(doc)) {
		gb_problem_set(p, 500, "openapi", "OpenAPI document", "", "base: %d:%d: %s",
			       jerr.line, jerr.column, jerr.text);
		goto cleanup;
	}
	schemas = gb_oa_path(doc, schemas_path);
	if (gb_openapi_spec_schemas(schemas, p))
		goto cleanup;
	if (examples != NULL) {
		ex = json_loadb(examples, examples_len, JSON_REJECT_DUPLICATES, &jerr);
		if (!json_is_object(ex)) {
			gb_problem_set(p, 500, "openapi", "OpenAPI document", "",
				       "examples: %d:%d: %s", jerr.line, jerr.column,
				       ex ? "not an object" : jerr.text);
			goto cleanup;
		}
		json_object_foreach(ex, key, v)
			if (gb_oa_example(doc, key, v, p))
				goto cleanup;
	}
	text = gb_oa_dump(doc, out_len);
	if (text == NULL) {
		gb_oa_fail(p, "out of memory");
		goto cleanup;
	}
	*out = text;
	rc = 0;
cleanup:
	json_decref(doc);
	json_decref(ex);
	return rc;
}
