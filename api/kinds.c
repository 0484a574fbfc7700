/*
 * kinds.c: the table of job kinds of this build, and the mapping of core failures to
 * problems that every kind shares.
 */
#include "api/desc.h"

#include <ctype.h>
#include <stdio.h>

const gb_kind *const gb_kind_table[] = { &gb_kind_simulate, &gb_kind_bifurcation,
					 &gb_kind_lyapunov, &gb_kind_stability, &gb_kind_ihb,
					 &gb_kind_basin, &gb_kind_control, NULL };

const char *const gb_job_kinds[] = { "simulate", "bifurcation", "lyapunov", "stability",
				     "ihb", "basin", "control", NULL };

gb_status gb_core_failed(gb_status s, const gb_error *err, gb_problem *p)
{
	char ptr[sizeof err->field + 1] = "";

	if (s == GB_ECANCELED) {
		gb_problem_set(p, 409, "cancelled", NULL, "", "the job was cancelled");
	} else if (s == GB_EINVAL) {
		if (err->field[0] != '\0')
			snprintf(ptr, sizeof ptr, "/%s", err->field);
		gb_problem_set(p, 422, "job-failed", NULL, ptr, "%s", err->msg);
	} else {
		gb_problem_set(p, 500, "job-failed", NULL, "", "%s: %s", gb_status_str(s),
			       err->msg[0] ? err->msg : "the computation failed");
	}
	return s;
}

int gb_openapi_spec_schemas(json_t *schemas, gb_problem *p)
{
	json_t *one = json_array(), *map = json_object();
	size_t i;

	if (one == NULL || map == NULL || gb_desc_shared_schemas(schemas))
		goto fail;
	for (i = 0; gb_kind_table[i] != NULL; i++) {
		const gb_kind *k = gb_kind_table[i];
		char name[64], ref[128];
		json_t *s = gb_desc_schema(k->fields, k->name, k->doc);

		snprintf(name, sizeof name, "%sSpec", k->name);
		name[0] = (char)toupper((unsigned char)name[0]);
		snprintf(ref, sizeof ref, "#/components/schemas/%s", name);
		if (s == NULL || json_object_set_new(schemas, name, s) != 0 ||
		    json_array_append_new(one, json_pack("{s:s}", "$ref", ref)) != 0 ||
		    json_object_set_new(map, k->name, json_string(ref)) != 0)
			goto fail;
	}
	if (json_object_set_new(schemas, "JobSpec", json_pack("{s:o,s:{s:s,s:o}}", "oneOf",
			one, "discriminator", "propertyName", "kind", "mapping", map)) != 0)
		goto fail_set;
	return 0;
fail:
	json_decref(one);
	json_decref(map);
fail_set:
	gb_problem_set(p, 500, "openapi", "OpenAPI document", "", "the spec schemas could "
		       "not be made (out of memory or a broken form hint)");
	return -1;
}
