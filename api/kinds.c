/*
 * kinds.c: the table of job kinds of this build, and the mapping of core failures to
 * problems that every kind shares.
 */
#include "api/internal.h"

#include <stdio.h>

const gb_kind *const gb_kind_table[] = { &gb_kind_simulate, &gb_kind_bifurcation,
					 &gb_kind_lyapunov, &gb_kind_stability, &gb_kind_ihb,
					 NULL };

const char *const gb_job_kinds[] = { "simulate", "bifurcation", "lyapunov", "stability",
				     "ihb", NULL };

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
