/*
 * test_desc.c: the field descriptions of api/ (desc.h) against what they replaced and
 * against the core.
 *
 *   - the corpus (corpus/specs.jsonl, 4168 specs: every spec literal of the api tests
 *     and the figure specs, and each field of each kind set to valid, boundary and wrong
 *     values): each parses to the canonical text, or fails with the status, type and
 *     pointer, of corpus/expected.txt, written by the validators before the rewrite
 *     (every canonical text identical, so no job id changed), but for line 1: its
 *     coefficients.x3 was read and dropped, and is refused since (issue 16);
 *   - the model rows cover every model field, and the bounds they state in the schema
 *     are the ones gb_model_check enforces (just inside accepted, just outside refused
 *     with the field's pointer);
 *   - the integrator's method families partition gb_stepper_names by adaptivity;
 *   - every kind's schema lists exactly its rows, and every constant default of a
 *     number lies within the row's own bounds.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api/desc.h"
#include "core/model.h"
#include "core/ode.h"
#include "tests/test.h"

/* One line of a file (malloc'd, without the newline), NULL at the end. */
static char *read_line(FILE *f)
{
	char *line = NULL;
	size_t cap = 0;
	ssize_t n = getline(&line, &cap, f);

	if (n <= 0) {
		free(line);
		return NULL;
	}
	if (line[n - 1] == '\n')
		line[n - 1] = '\0';
	return line;
}

static void test_corpus(const char *dir)
{
	char path[1024];
	FILE *fs, *fe;
	char *spec, *want;
	size_t n = 0, ok = 0;

	snprintf(path, sizeof path, "%s/specs.jsonl", dir);
	fs = fopen(path, "r");
	snprintf(path, sizeof path, "%s/expected.txt", dir);
	fe = fopen(path, "r");
	GB_CHECK(fs != NULL && fe != NULL, "corpus files in %s", dir);
	if (fs == NULL || fe == NULL)
		goto done;
	while ((spec = read_line(fs)) != NULL) {
		gb_problem p = { 0 };
		gb_job *job = gb_job_parse(spec, strlen(spec), &p);
		char *got;
		size_t len;

		want = read_line(fe);
		len = (job ? gb_job_canonical_len(job) : 0) + 512;
		got = malloc(len);
		if (got == NULL)
			break;
		if (job != NULL)
			snprintf(got, len, "OK %s", gb_job_canonical(job));
		else
			snprintf(got, len, "ERR %d %s %s", p.status, p.type, p.pointer);
		/* the expected line of an error may end with its pointer "" */
		while (strlen(got) > 0 && got[strlen(got) - 1] == ' ')
			got[strlen(got) - 1] = '\0';
		if (want != NULL)
			while (strlen(want) > 0 && want[strlen(want) - 1] == ' ')
				want[strlen(want) - 1] = '\0';
		GB_CHECK(want != NULL && strcmp(got, want) == 0,
			 "corpus line %zu: %s\n  got  %s\n  want %s", n + 1, spec, got,
			 want ? want : "(none)");
		ok += job != NULL;
		n++;
		gb_job_free(job);
		free(got);
		free(spec);
		free(want);
	}
	GB_CHECK(n == 4168 && ok == 855, "corpus: %zu specs, %zu valid (4168, 855)", n, ok);
done:
	if (fs != NULL)
		fclose(fs);
	if (fe != NULL)
		fclose(fe);
}

/* The model's value v for field name in a spec; 0 when accepted. */
static int model_rejects(const char *name, double v, char *ptr, size_t size)
{
	char spec[256];
	gb_problem p = { 0 };
	gb_job *job;

	snprintf(spec, sizeof spec, "{\"kind\":\"stability\",\"model\":{\"%s\":%.17g}}",
		 name, v);
	job = gb_job_parse(spec, strlen(spec), &p);
	gb_job_free(job);
	snprintf(ptr, size, "%s", p.pointer);
	return job == NULL;
}

static void test_model_rows(void)
{
	int seen[GB_MODEL_NFIELDS] = { 0 }, i, k;
	char ptr[256], want[64];

	GB_CHECK(strcmp(gb_model_field_names[8], "gamma") == 0,
		 "index 8 is gamma (the sweeps' default parameter)");
	for (i = 0; gb_model_rows[i].name != NULL; i++) {
		const gb_fdesc *f = &gb_model_rows[i];

		for (k = 0; k < GB_MODEL_NFIELDS; k++)
			if (strcmp(gb_model_field_names[k], f->name) == 0)
				seen[k]++;
		snprintf(want, sizeof want, "/model/%s", f->name);
		GB_CHECK((f->flags & GB_FD_MIN) && (f->flags & GB_FD_MAX), "%s bounded", f->name);
		/* above the largest magnitude: refused at the field */
		GB_CHECK(model_rejects(f->name, f->hi * (1 + 1e-9), ptr, sizeof ptr) &&
			 strcmp(ptr, want) == 0, "%s above %g refused at %s", f->name, f->hi,
			 ptr);
		if (f->lo == 0 && !(f->flags & GB_FD_MIN_OPEN)) {
			GB_CHECK(!model_rejects(f->name, 0, ptr, sizeof ptr), "%s = 0 accepted",
				 f->name);
			GB_CHECK(model_rejects(f->name, -1e-9, ptr, sizeof ptr) &&
				 strcmp(ptr, want) == 0, "%s < 0 refused at %s", f->name, ptr);
		} else if (f->lo == 0) {
			GB_CHECK(model_rejects(f->name, 0, ptr, sizeof ptr) &&
				 strcmp(ptr, want) == 0, "%s = 0 refused at %s", f->name, ptr);
		} else {
			GB_CHECK(f->lo == -f->hi, "%s: symmetric bounds", f->name);
		}
	}
	for (k = 0; k < GB_MODEL_NFIELDS; k++)
		GB_CHECK(seen[k] == 1, "model field %s described once", gb_model_field_names[k]);
}

static int in_list(const char *const names[], const char *s)
{
	size_t i;

	for (i = 0; names[i] != NULL; i++)
		if (strcmp(names[i], s) == 0)
			return 1;
	return 0;
}

static void test_method_families(void)
{
	size_t i, n = 0;

	for (i = 0; gb_stepper_names[i] != NULL; i++) {
		const gb_stepper_type *t = gb_stepper_find(gb_stepper_names[i]);
		int a = in_list(gb_adaptive_names, gb_stepper_names[i]);
		int x = in_list(gb_fixed_names, gb_stepper_names[i]);

		GB_CHECK(t != NULL && a + x == 1 && a == t->adaptive,
			 "%s in exactly its family", gb_stepper_names[i]);
		n++;
	}
	for (i = 0; gb_adaptive_names[i] != NULL; i++)
		n--;
	for (i = 0; gb_fixed_names[i] != NULL; i++)
		n--;
	GB_CHECK(n == 0, "the families hold only the build's methods");
}

static void check_rows(const gb_fdesc *f, const char *where)
{
	for (; f->name != NULL; f++) {
		if (f->type == GB_F_OBJECT)
			check_rows(f->sub, f->name);
		if ((f->type != GB_F_NUMBER && f->type != GB_F_INTEGER) || f->dflt_rule ||
		    (f->flags & (GB_FD_OPTIONAL | GB_FD_REQUIRED | GB_FD_CORE_BOUNDS)))
			continue;
		GB_CHECK((!(f->flags & GB_FD_MIN) || (f->flags & GB_FD_MIN_OPEN ? f->dflt > f->lo
						     : f->dflt >= f->lo)) &&
			 (!(f->flags & GB_FD_MAX) || (f->flags & GB_FD_MAX_OPEN ? f->dflt < f->hi
						     : f->dflt <= f->hi)),
			 "%s/%s: default %g within its bounds", where, f->name, f->dflt);
		GB_CHECK(f->type != GB_F_INTEGER || f->dflt == floor(f->dflt),
			 "%s/%s: integer default", where, f->name);
	}
}

static void test_schemas(void)
{
	json_t *schemas = json_object();
	gb_problem p = { 0 };
	size_t i, r;

	GB_CHECK(gb_openapi_spec_schemas(schemas, &p) == 0, "spec schemas: %s", p.detail);
	for (i = 0; gb_kind_table[i] != NULL; i++) {
		const gb_kind *k = gb_kind_table[i];
		char name[64];
		json_t *props;

		snprintf(name, sizeof name, "%c%sSpec", k->name[0] - 'a' + 'A', k->name + 1);
		props = json_object_get(json_object_get(schemas, name), "properties");
		GB_CHECK(props != NULL, "schema %s", name);
		for (r = 0; k->fields[r].name != NULL; r++)
			GB_CHECK(json_object_get(props, k->fields[r].name) != NULL, "%s.%s",
				 name, k->fields[r].name);
		GB_CHECK(json_object_size(props) == r, "%s: %zu properties, %zu rows", name,
			 json_object_size(props), r);
		check_rows(k->fields, k->name);
	}
	GB_CHECK(json_object_get(schemas, "Model") && json_object_get(schemas, "State") &&
		 json_object_get(schemas, "JobSpec"), "shared schemas");
	json_decref(schemas);
}

/* gimbal fields: the tables from the same description. */
static void test_fields_markdown(void)
{
	char *t = gb_fields_markdown("simulate"), *u = gb_fields_markdown("nope");
	size_t i;

	GB_CHECK(t != NULL && strstr(t, "| `/t_end` | number or `{\"periods\": n}` | 20 T (T = 2 pi / eta) | (0, "
				      "10000000] |") != NULL &&
		 strstr(t, "| `/output/spectrum/segments` | integer | `8` | [1, 4096] |"),
		 "simulate's table: %s", t ? t : "(null)");
	GB_CHECK(u == NULL, "no table for an unknown kind");
	for (i = 0; gb_job_kinds[i] != NULL; i++) {
		char *k = gb_fields_markdown(gb_job_kinds[i]);

		GB_CHECK(k != NULL && strstr(k, "| `/model/gamma` |") != NULL, "%s's table",
			 gb_job_kinds[i]);
		free(k);
	}
	free(t);
}

int main(int argc, char **argv)
{
	test_fields_markdown();
	test_corpus(argc > 1 ? argv[1] : "tests/api/corpus");
	test_model_rows();
	test_method_families();
	test_schemas();
	return gb_test_done();
}
