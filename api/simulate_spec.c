/*
 * simulate_spec.c: the simulate job spec, JSON -> gb_simulate_spec, and its canonical text.
 *
 *   {"kind":"simulate",
 *    "model": {J11 J12 J13 J22 J23 J33 k1 k2 gamma eta},  default: the paper's, gamma 2.7
 *    "initial": [x1, x2, x3],                             default [1, 3, 0]
 *    "t_end": > 0, <= 1e7,                                default 20 T, T = 2 pi / eta
 *    "transient": 0 <= transient < t_end,                 default 0
 *    "integrator": {"error": 1e-6}                               (default: the service
 *                                                                  picks the method)
 *    "integrator": {"method": "dopri5", "rtol", "atol", "hmax",  (adaptive methods;
 *                   "estimate": "none"|"prefix"|"full"}           estimate default prefix)
 *               or {"method": "rk4", "h"}                          (fixed-step methods)
 *                  (t_end / h and t_end / hmax at most 1e9 steps)
 *    "output": {"max_points": 2 .. GB_SIMULATE_MAX_POINTS_LIMIT,
 *               "spectrum": {                  (absent: no spectrum)
 *                  "component": 0 | 1 | 2,     index into the state: x1 = alpha_dot,
 *                                              x2 = beta, x3 = beta_dot; default 2
 *                  "segments": 1 .. 4096,      Welch segments, default 8
 *                  "overlap": 0 .. 0.95,       default 0.5
 *                  "samples": 256 .. 2^22,     default: the power of two giving >= 256
 *                                              per forcing period over [transient, t_end]
 *                  "max_bins": 16 .. 65536}}}  most PSD values returned, default 2048
 *      (with at least 8 samples per period and 12 forcing periods per segment: see
 *       gb_simulate_spectrum_check, whose field names the pointer of a refusal)
 *
 * Validation order, so that the first error reported is deterministic: at each level the
 * unknown keys first (in document order), then the known fields in the order above;
 * inside an object, its fields in the order listed. The model is read first because the
 * defaults and bounds of the times and of h depend on its period.
 *
 * The canonical text writes every field, defaults included, keys sorted bytewise at
 * every level (the order below is that sort, checked by the tests), numbers by
 * gb_canon_double. It is itself a spec that parses back to the same text.
 */
#include "api/internal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core/model.h"
#include "core/ode.h"

#define GB_SIM_T_END_MAX 1e7          /* largest t_end: bounds the work of one job */
#define GB_SIM_PERIODS_DEFAULT 20.0   /* default t_end, in forcing periods */

/* simulate takes {"error": E} (default 1e-6) or any method, with the estimate field. */
static const gb_integrator_rules gb_sim_integrator_rules = {
	.allow_error = 1, .default_error = 1e-6, .default_method = NULL, .default_rtol = 0,
	.estimate = 1,
};

static const char *const gb_sim_keys[] = {
	"kind", "model", "initial", "t_end", "transient", "integrator", "output", NULL
};
static const char *const gb_sim_output_keys[] = {"max_points", "spectrum", NULL};
static const char *const gb_sim_spectrum_keys[] = {
	"component", "segments", "overlap", "samples", "max_bins", NULL
};

/* An integer field of output.spectrum (absent: dflt); |value| <= 1e9 so it casts. */
static int gb_sim_spectrum_int(const json_t *obj, const char *key, double dflt, double *d,
			       gb_problem *p)
{
	char ptr[64];

	if (gb_field_number_opt(obj, "/output/spectrum", key, dflt, d, NULL, p))
		return -1;
	snprintf(ptr, sizeof ptr, "/output/spectrum/%s", key);
	if (*d != floor(*d))
		return gb_problem_set(p, 422, "invalid-type", NULL, ptr,
				      "%s = %.17g must be an integer", key, *d);
	if (!(*d >= 0 && *d <= 1e9))
		return gb_problem_set(p, 422, "out-of-range", NULL, ptr,
				      "%s = %.17g is out of range", key, *d);
	return 0;
}

/* "spectrum" in output (s's model and times already valid). */
static int gb_sim_parse_spectrum(const json_t *out, gb_simulate_spec *s, gb_problem *p)
{
	gb_simulate_spectrum *q = &s->spectrum;
	const json_t *obj;
	gb_error err = {0};
	char ptr[sizeof err.field + 1];
	double d;

	if (gb_spec_object(out, "/output", "spectrum", &obj, p))
		return -1;
	if (obj == NULL)
		return 0;
	if (gb_field_check_keys(obj, "/output/spectrum", gb_sim_spectrum_keys, p))
		return -1;
	if (gb_sim_spectrum_int(obj, "component", 2, &d, p))
		return -1;
	q->component = (int)d;
	if (gb_sim_spectrum_int(obj, "segments", GB_SPECTRUM_SEGMENTS_DEFAULT, &d, p))
		return -1;
	q->segments = (size_t)d;
	if (gb_field_number_opt(obj, "/output/spectrum", "overlap",
				GB_SPECTRUM_OVERLAP_DEFAULT, &q->overlap, NULL, p))
		return -1;
	if (json_object_get(obj, "samples") == NULL) {
		q->samples = gb_simulate_spectrum_default_samples(s);
	} else {
		if (gb_sim_spectrum_int(obj, "samples", 0, &d, p))
			return -1;
		/* 0 would read as "no spectrum" in the core: refused, not ignored. */
		if (d == 0)
			return gb_problem_set(p, 422, "out-of-range", NULL,
					      "/output/spectrum/samples", "samples must be in "
					      "[%d, %d]", GB_SPECTRUM_MIN_SAMPLES,
					      GB_SPECTRUM_MAX_SAMPLES);
		q->samples = (size_t)d;
	}
	if (gb_sim_spectrum_int(obj, "max_bins", GB_SPECTRUM_MAX_BINS_DEFAULT, &d, p))
		return -1;
	q->max_bins = (size_t)d;
	if (gb_simulate_spectrum_check(s, &err) == GB_OK)
		return 0;
	snprintf(ptr, sizeof ptr, "/%s", err.field);
	return gb_problem_set(p, 422, "out-of-range", NULL, ptr, "%s", err.msg);
}

/* t_end and transient, after the model (their default and bounds use the period T). */
static int gb_sim_parse_times(const json_t *root, gb_simulate_job *sj, gb_problem *p)
{
	gb_simulate_spec *s = &sj->spec;
	double T = sj->period, sections;
	int given;

	if (gb_field_number_opt(root, "", "t_end", GB_SIM_PERIODS_DEFAULT * T, &s->t_end,
				&given, p))
		return -1;
	if (!(s->t_end > 0.0 && s->t_end <= GB_SIM_T_END_MAX))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/t_end",
				      "%st_end = %.17g must be > 0 and <= %g",
				      given ? "" : "the default 20 T: ", s->t_end,
				      GB_SIM_T_END_MAX);
	if (gb_field_number_opt(root, "", "transient", 0.0, &s->transient, NULL, p))
		return -1;
	if (!(s->transient >= 0.0 && s->transient < s->t_end))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/transient",
				      "transient = %.17g must be >= 0 and < t_end = %.17g",
				      s->transient, s->t_end);
	/*
	 * Every section time n T in [transient, t_end] is returned: bound their number as
	 * the trajectory's, or a fast forcing would ask for more points than memory holds.
	 */
	sections = floor(s->t_end / T) - ceil(s->transient / T) + 1.0;
	if (sections > (double)GB_SIMULATE_MAX_POINTS_LIMIT)
		return gb_problem_set(p, 422, "out-of-range", NULL, "/t_end",
				      "the run crosses %.0f section times tau = n T (T = %.17g), "
				      "more than the %d that a result holds: shorten t_end or "
				      "raise transient", sections, T, GB_SIMULATE_MAX_POINTS_LIMIT);
	return 0;
}

static int gb_sim_parse_output(const json_t *root, gb_simulate_spec *s, gb_problem *p)
{
	const json_t *obj;
	double d;

	s->max_points = GB_SIMULATE_MAX_POINTS_DEFAULT;
	if (gb_spec_object(root, "", "output", &obj, p))
		return -1;
	if (obj == NULL)
		return 0;
	if (gb_field_check_keys(obj, "/output", gb_sim_output_keys, p))
		return -1;
	if (gb_field_number_opt(obj, "/output", "max_points", GB_SIMULATE_MAX_POINTS_DEFAULT,
				&d, NULL, p))
		return -1;
	if (d != floor(d))
		return gb_problem_set(p, 422, "invalid-type", NULL, "/output/max_points",
				      "max_points = %.17g must be an integer", d);
	if (!(d >= 2.0 && d <= (double)GB_SIMULATE_MAX_POINTS_LIMIT))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/output/max_points",
				      "max_points = %.17g must be in [2, %d]", d,
				      GB_SIMULATE_MAX_POINTS_LIMIT);
	s->max_points = (size_t)d;
	return gb_sim_parse_spectrum(obj, s, p);
}

int gb_simulate_job_parse(const json_t *root, gb_simulate_job *sj, gb_problem *p)
{
	gb_simulate_spec *s = &sj->spec;

	memset(sj, 0, sizeof *sj);
	if (gb_field_check_keys(root, "", gb_sim_keys, p))
		return -1;
	if (gb_spec_parse_model(root, &s->model, p))
		return -1;
	sj->period = gb_model_period(&s->model);
	s->initial[0] = 1.0;
	s->initial[1] = 3.0;
	s->initial[2] = 0.0;
	if (gb_spec_parse_state(root, "initial", &s->model, s->initial, p))
		return -1;
	if (gb_sim_parse_times(root, sj, p))
		return -1;
	if (gb_integrator_parse(root, &gb_sim_integrator_rules, sj->period, s->t_end, "/t_end",
				&sj->integ, p))
		return -1;
	s->method = sj->integ.method;
	s->ode = sj->integ.ode;
	s->target_error = sj->integ.target_error;
	s->estimate = sj->integ.estimate;
	return gb_sim_parse_output(root, s, p);
}

void gb_simulate_job_canonical(const gb_simulate_job *sj, gb_strbuf *b)
{
	const gb_simulate_spec *s = &sj->spec;
	char num[32];

	gb_spec_canon_state(b, "{", "initial", s->initial);
	gb_strbuf_add(b, ",");
	gb_integrator_canonical(&sj->integ, &gb_sim_integrator_rules, b);
	gb_strbuf_add(b, ",\"kind\":\"simulate\",");
	gb_spec_canon_model(&s->model, b);
	snprintf(num, sizeof num, "%zu", s->max_points);
	gb_strbuf_add(b, ",\"output\":{\"max_points\":");
	gb_strbuf_add(b, num);
	if (s->spectrum.samples > 0) {
		const gb_simulate_spectrum *q = &s->spectrum;

		snprintf(num, sizeof num, "%d", q->component);
		gb_strbuf_add(b, ",\"spectrum\":{\"component\":");
		gb_strbuf_add(b, num);
		snprintf(num, sizeof num, "%zu", q->max_bins);
		gb_strbuf_add(b, ",\"max_bins\":");
		gb_strbuf_add(b, num);
		gb_spec_canon_num(b, ",", "overlap", q->overlap);
		snprintf(num, sizeof num, "%zu", q->samples);
		gb_strbuf_add(b, ",\"samples\":");
		gb_strbuf_add(b, num);
		snprintf(num, sizeof num, "%zu", q->segments);
		gb_strbuf_add(b, ",\"segments\":");
		gb_strbuf_add(b, num);
		gb_strbuf_add(b, "}");
	}
	gb_strbuf_add(b, "}");
	gb_spec_canon_num(b, ",", "t_end", s->t_end);
	gb_spec_canon_num(b, ",", "transient", s->transient);
	gb_strbuf_add(b, "}");
}
