/*
 * sweep.c: a sweep over one model parameter or one of model.torque's (torque.value,
 * torque.amplitude, torque.omega), shared by the bifurcation and lyapunov kinds: the
 * values row (an explicit list, or made from from, to and count), each value checked
 * with gb_model_check (a torque's against its field's bounds, the torque's type against
 * the parameter). The rows themselves: GB_SWEEP_ROWS in desc.h.
 */
#include "api/desc.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>


const char *const gb_sweep_parameter_names[GB_SWEEP_NPARAMS + 1] = {
	"J11", "J12", "J13", "J22", "J23", "J33", "k1", "k2", "gamma", "eta",
	"torque.value", "torque.amplitude", "torque.omega", NULL
};

void gb_sweep_apply(int parameter, double v, gb_model *m, gb_torque *q)
{
	if (parameter < GB_MODEL_NFIELDS)
		*gb_model_field(m, parameter) = v;
	else if (parameter == GB_SWEEP_TORQUE_OMEGA)
		q->omega = v;
	else
		q->amplitude = v;    /* torque.value and torque.amplitude */
}

/* The torque type a torque parameter needs: 1 when q has it. */
static int gb_sweep_torque_fits(int parameter, const gb_torque *q)
{
	if (q == NULL)
		return 0;
	if (parameter == GB_SWEEP_TORQUE_VALUE)
		return q->kind == GB_TORQUE_CONSTANT;
	if (parameter == GB_SWEEP_TORQUE_AMPLITUDE)
		return q->kind == GB_TORQUE_PERIODIC || q->kind == GB_TORQUE_SQUARE;
	return q->kind == GB_TORQUE_PERIODIC;
}

/*
 * Every value must give a valid body (model parameters: gb_model_check) or a valid
 * torque (the bounds of model.torque's fields): checked here, with the value's pointer.
 */
static int gb_sweep_check_values(const gb_sweep *sw, const gb_model *base_model,
				 const gb_torque *base_torque, const char *base,
				 gb_problem *p)
{
	static const char *const need[] = { "a constant", "a periodic or square",
					    "a periodic" };
	static const char *const have[] = { "none", "a constant one", "a periodic one",
					    "a square one" };
	size_t i;

	if (sw->parameter >= GB_MODEL_NFIELDS &&
	    !gb_sweep_torque_fits(sw->parameter, base_torque)) {
		char ptr[96];

		gb_pointer_join(ptr, sizeof ptr, base, "parameter");
		return gb_problem_set(p, 422, "invalid-combination", NULL, ptr,
				      "a sweep over %s needs %s model.torque (the model has %s)",
				      gb_sweep_parameter_names[sw->parameter],
				      need[sw->parameter - GB_MODEL_NFIELDS],
				      base_torque ? have[base_torque->kind] : "none: this kind "
				      "takes no torque");
	}
	for (i = 0; i < sw->count; i++) {
		gb_model m = *base_model;
		gb_error err = {0};
		char ptr[96];
		const char *type = "invalid-physics";
		int bad;

		if (!isfinite(sw->values[i]))
			return -1;
		if (sw->parameter < GB_MODEL_NFIELDS) {
			*gb_model_field(&m, sw->parameter) = sw->values[i];
			bad = gb_model_check(&m, &err) != GB_OK;
		} else {   /* the bounds of model.torque's value, amplitude and omega */
			double v = sw->values[i];

			type = "out-of-range";
			bad = !(fabs(v) <= GB_MODEL_VALUE_MAX) ||
			      (sw->parameter == GB_SWEEP_TORQUE_OMEGA && v < 0);
			snprintf(err.msg, sizeof err.msg, "must be in [%g, %g]",
				 sw->parameter == GB_SWEEP_TORQUE_OMEGA ? 0 : -GB_MODEL_VALUE_MAX,
				 GB_MODEL_VALUE_MAX);
		}
		if (!bad)
			continue;
		if (sw->listed) {
			char b2[80];

			snprintf(b2, sizeof b2, "%s/values", base);
			gb_pointer_index(ptr, sizeof ptr, b2, i);
		} else {
			snprintf(ptr, sizeof ptr, "%s/%s", base, i == 0 ? "from" : "to");
		}
		return gb_problem_set(p, 422, type, NULL, ptr,
				      "at %s = %.17g: %s", gb_sweep_parameter_names[sw->parameter],
				      sw->values[i], err.msg);
	}
	return 0;
}

/*
 * The "values" row: an explicit list, or the count values from from to to (made here,
 * after the rows parameter, mode, from, to and count have been read); each value gives
 * a valid body.
 */
static int gb_fc_values_parse(const json_t *obj, const char *base, const gb_fdesc *f,
			      gb_fctx *c, gb_problem *p)
{
	gb_sweep *sw = GB_FD_AT(c->spec, f->off, gb_sweep);
	const json_t *vals = json_object_get(obj, "values");
	const char *pname = gb_sweep_parameter_names[sw->parameter];
	char ptr[96];
	size_t i;
	int k;

	sw->follow = sw->mode == 0;
	if (vals != NULL) {
		const char *other[] = { "from", "to", "count" };

		for (k = 0; k < 3; k++)
			if (json_object_get(obj, other[k]) != NULL) {
				gb_pointer_join(ptr, sizeof ptr, base, other[k]);
				return gb_problem_set(p, 422, "unknown-field", NULL, ptr,
						      "%s does not apply with an explicit values "
						      "array (give one or the other)", other[k]);
			}
		gb_pointer_join(ptr, sizeof ptr, base, "values");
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
		if (strcmp(pname, "gamma") != 0 && (!sw->has_from || !sw->has_to)) {
			gb_pointer_join(ptr, sizeof ptr, base, sw->has_from ? "to" : "from");
			return gb_problem_set(p, 422, "missing-field", NULL, ptr,
					      "a sweep over %s needs from and to (or values)", pname);
		}
		if (sw->count_in == 1 && sw->from != sw->to) {
			gb_pointer_join(ptr, sizeof ptr, base, "count");
			return gb_problem_set(p, 422, "out-of-range", NULL, ptr,
					      "count 1 needs from = to");
		}
		sw->count = (size_t)sw->count_in;
		sw->values = malloc(sw->count * sizeof *sw->values);
		if (sw->values == NULL)
			return gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		for (i = 0; i < sw->count; i++)
			sw->values[i] = sw->count == 1 ? sw->from : (i + 1 == sw->count ? sw->to :
				sw->from + (sw->to - sw->from) * (double)i / (double)(sw->count - 1));
	}
	return gb_sweep_check_values(sw, c->model, c->torque, base, p);
}

static int gb_fc_values_canonical(const gb_fdesc *f, const void *spec, gb_strbuf *b)
{
	const gb_sweep *sw = GB_FD_AT(spec, f->off, const gb_sweep);
	size_t i;

	gb_strbuf_add(b, "[");
	for (i = 0; i < sw->count; i++) {
		gb_strbuf_add(b, i ? "," : "");
		gb_strbuf_add_double(b, sw->values[i]);
	}
	gb_strbuf_add(b, "]");
	return 1;
}

static json_t *gb_fc_values_schema(const gb_fdesc *f)
{
	return json_pack("{s:s,s:i,s:i,s:{s:s},s:{s:b}}", "type", "array", "minItems", 1,
			 "maxItems", GB_SWEEP_COUNT_MAX, "items", "type", "number",
			 "x-gimbal-form", "hidden", 1);
}

const gb_fcustom gb_fc_values = { gb_fc_values_parse, gb_fc_values_canonical,
				  gb_fc_values_schema };

const char *const gb_sweep_modes[] = { "follow", "fixed", NULL };

void gb_sweep_clear(gb_sweep *sw)
{
	free(sw->values);
	sw->values = NULL;
}

