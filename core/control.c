/* control.c: one controlled run (see control.h). */
#include "core/control.h"

#include <stdlib.h>
#include <string.h>

gb_status gb_control_check(const gb_control_spec *s, gb_error *err)
{
	(void)s;
	return gb_error_set(err, GB_EINVAL, "", "control: not implemented yet");
}

gb_status gb_control_run(const gb_control_spec *s, gb_progress_fn progress, void *ctx,
			 gb_control_result *res, gb_error *err)
{
	(void)progress;
	(void)ctx;
	memset(res, 0, sizeof *res);
	return gb_control_check(s, err);
}

void gb_control_result_clear(gb_control_result *res)
{
	if (res == NULL)
		return;
	free(res->section_t);
	free(res->section_x);
	free(res->t);
	free(res->x);
	free(res->u);
	free(res->mu);
	free(res->effort_rms);
	free(res->effort_max);
	free(res->switching);
	memset(res, 0, sizeof *res);
}

double gb_control_g_eval(gb_control_g G, double s)
{
	(void)G;
	return s;
}
