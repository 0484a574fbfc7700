/*
 * simulate_spec.c: the simulate job spec, JSON -> gb_simulate_spec, and its canonical
 * text: every field described once in gb_simulate_rows (api/desc.h: name, type, bounds,
 * default or its rule, doc, form hints), from which come validation, defaults, the
 * canonical text and the OpenAPI schema (SimulateSpec). The model is read first because
 * the defaults and bounds of the times and of h depend on its period; the rules that
 * tie fields together (transient < t_end, the number of section times, the spectrum's
 * sampling against the run) are the checks next to the rows.
 */
#include "api/desc.h"

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "core/model.h"
#include "core/ode.h"

#define GB_SIM_T_END_MAX 1e7          /* largest t_end: bounds the work of one job */
#define GB_SIM_PERIODS_DEFAULT 20.0   /* default t_end, in forcing periods */

static double gb_sim_horizon(const gb_fctx *c)
{
	return ((const gb_simulate_job *)c->spec)->spec.t_end;
}

/* simulate takes {"error": E} (default 1e-6) or any method, with the estimate field. */
static const gb_integrator_rules gb_sim_integrator_rules = {
	.allow_error = 1, .default_error = 1e-6, .default_method = NULL, .default_rtol = 0,
	.estimate = 1, .horizon = gb_sim_horizon, .horizon_ptr = "/t_end",
};

static double gb_sim_t_end_default(const gb_fdesc *f, const gb_fctx *c)
{
	return GB_SIM_PERIODS_DEFAULT * c->T;
}

static double gb_sim_samples_default(const gb_fdesc *f, const gb_fctx *c)
{
	return (double)gb_simulate_spectrum_default_samples(
		&((const gb_simulate_job *)c->spec)->spec);
}

/* transient < t_end; every section time n T in [transient, t_end] is returned: their
 * number bounded as the trajectory's, or a fast forcing would ask for more points than
 * memory holds. */
static int gb_sim_check_transient(gb_fctx *c, const gb_fdesc *f, const char *ptr,
				  gb_problem *p)
{
	const gb_simulate_spec *s = &((const gb_simulate_job *)c->spec)->spec;
	double sections;

	if (!(s->transient < s->t_end))
		return gb_problem_set(p, 422, "out-of-range", NULL, ptr,
				      "transient = %.17g must be >= 0 and < t_end = %.17g",
				      s->transient, s->t_end);
	sections = floor(s->t_end / c->T) - ceil(s->transient / c->T) + 1.0;
	if (sections > (double)GB_SIMULATE_MAX_POINTS_LIMIT)
		return gb_problem_set(p, 422, "out-of-range", NULL, "/t_end",
				      "the run crosses %.0f section times tau = n T (T = %.17g), "
				      "more than the %d that a result holds: shorten t_end or "
				      "raise transient", sections, c->T, GB_SIMULATE_MAX_POINTS_LIMIT);
	return 0;
}

/* The integrator's choices into the core spec. */
static int gb_sim_check_integrator(gb_fctx *c, const gb_fdesc *f, const char *ptr,
				   gb_problem *p)
{
	gb_simulate_job *sj = c->spec;

	sj->spec.method = sj->integ.method;
	sj->spec.ode = sj->integ.ode;
	sj->spec.target_error = sj->integ.target_error;
	sj->spec.estimate = sj->integ.estimate;
	return gb_torque_check_work(&sj->spec.torque, sj->spec.t_end, 1.0, "t_end", p);
}

/* The spectrum's rules that tie it to the run (gb_simulate_spectrum_check). */
static int gb_sim_check_spectrum(gb_fctx *c, const gb_fdesc *f, const char *ptr,
				 gb_problem *p)
{
	gb_simulate_job *sj = c->spec;
	gb_error err = {0};
	char at[sizeof err.field + 1];

	if (!sj->has_spectrum || gb_simulate_spectrum_check(&sj->spec, &err) == GB_OK)
		return 0;
	snprintf(at, sizeof at, "/%s", err.field);
	return gb_problem_set(p, 422, "out-of-range", NULL, at, "%s", err.msg);
}

#define SPEC(m) offsetof(gb_simulate_job, spec.m)

static const gb_fdesc gb_sim_spectrum_rows[] = {
	{ .name = "component", .type = GB_F_INTEGER, .off = SPEC(spectrum.component),
	  .flags = GB_FD_AS_INT | GB_FD_MIN | GB_FD_MAX, .lo = 0, .hi = 2, .dflt = 2,
	  .doc = "The state component: 0 alpha_dot, 1 beta, 2 beta_dot.",
	  .form = "{\"hint\":\"0 alpha_dot, 1 beta, 2 beta_dot\"}" },
	{ .name = "segments", .type = GB_F_INTEGER, .off = SPEC(spectrum.segments),
	  .flags = GB_FD_AS_SIZE | GB_FD_MIN | GB_FD_MAX, .lo = 1,
	  .hi = GB_SPECTRUM_SEGMENTS_MAX, .dflt = GB_SPECTRUM_SEGMENTS_DEFAULT,
	  .doc = "Welch segments averaged (each of at least 12 forcing periods)." },
	{ .name = "overlap", .type = GB_F_NUMBER, .off = SPEC(spectrum.overlap),
	  .flags = GB_FD_MIN | GB_FD_MAX, .lo = 0, .hi = 0.95,
	  .dflt = GB_SPECTRUM_OVERLAP_DEFAULT, .doc = "Overlap of consecutive segments." },
	{ .name = "samples", .type = GB_F_INTEGER, .off = SPEC(spectrum.samples),
	  .flags = GB_FD_AS_SIZE | GB_FD_MIN | GB_FD_MAX, .lo = GB_SPECTRUM_MIN_SAMPLES,
	  .hi = GB_SPECTRUM_MAX_SAMPLES, .dflt_rule = gb_sim_samples_default,
	  .dflt_doc = "the power of two giving at least 256 samples per forcing period over "
	  "[transient, t_end]", .doc = "Evenly spaced samples of the signal (by dense "
	  "output), at least 8 per forcing period.",
	  .form = "{\"more\":true,\"placeholder\":\"automatic\"}" },
	{ .name = "max_bins", .type = GB_F_INTEGER, .off = SPEC(spectrum.max_bins),
	  .flags = GB_FD_AS_SIZE | GB_FD_MIN | GB_FD_MAX, .lo = 16,
	  .hi = GB_SPECTRUM_MAX_BINS_LIMIT, .dflt = GB_SPECTRUM_MAX_BINS_DEFAULT,
	  .doc = "Most PSD values returned (adjacent bins averaged down to it)." },
	{ .name = NULL }
};

static const gb_fdesc gb_sim_output_rows[] = {
	{ .name = "max_points", .type = GB_F_INTEGER, .off = SPEC(max_points),
	  .flags = GB_FD_AS_SIZE | GB_FD_MIN | GB_FD_MAX, .lo = 2,
	  .hi = GB_SIMULATE_MAX_POINTS_LIMIT, .dflt = GB_SIMULATE_MAX_POINTS_DEFAULT,
	  .doc = "Samples of the trajectory returned in t and x (evenly spaced, by dense "
	  "output).", .form = "{\"group\":\"Run\"}" },
	{ .name = "spectrum", .type = GB_F_OBJECT, .sub = gb_sim_spectrum_rows,
	  .given_off = offsetof(gb_simulate_job, has_spectrum), .check = gb_sim_check_spectrum,
	  .doc = "The power spectrum (Welch, Hann window) of one state component over "
	  "[transient, t_end]; absent: none. Needs at least 8 samples per forcing period and "
	  "segments of at least 12 forcing periods.",
	  .form = "{\"label\":\"Power spectrum\",\"toggle\":true}" },
	{ .name = NULL }
};

static const double gb_sim_initial[3] = { 1.0, 3.0, 0.0 };
static const gb_model_arg gb_sim_model_arg = { SPEC(torque) };

const gb_fdesc gb_simulate_rows[] = {
	{ .name = "kind", .type = GB_F_KIND },
	{ .name = "model", .type = GB_F_CUSTOM, .off = SPEC(model), .custom = &gb_fc_model,
	  .arg = &gb_sim_model_arg },
	{ .name = "initial", .type = GB_F_STATE, .off = SPEC(initial),
	  .dflt_state = gb_sim_initial, .doc = "The state at tau = 0.",
	  .form = "{\"group\":\"Run\"}" },
	{ .name = "t_end", .type = GB_F_NUMBER, .off = SPEC(t_end),
	  .flags = GB_FD_MIN | GB_FD_MIN_OPEN | GB_FD_MAX | GB_FD_TIME, .lo = 0,
	  .hi = GB_SIM_T_END_MAX, .dflt_rule = gb_sim_t_end_default,
	  .dflt_doc = "20 T (T = 2 pi / eta)",
	  .doc = "End of the run, in tau units, or {\"periods\": n} for n T.",
	  .form = "{\"group\":\"Run\",\"hint\":\"tau units, or 20 T (forcing periods)\",\"placeholder\":\"20 T\"}" },
	{ .name = "transient", .type = GB_F_NUMBER, .off = SPEC(transient),
	  .flags = GB_FD_MIN | GB_FD_TIME, .lo = 0, .dflt = 0, .check = gb_sim_check_transient,
	  .doc = "Time before which no output or section point is kept, in tau units or "
	  "{\"periods\": n} for n T; < t_end.",
	  .form = "{\"group\":\"Run\",\"hint\":\"tau units, or 300 T (forcing periods)\"}" },
	{ .name = "integrator", .type = GB_F_CUSTOM, .off = offsetof(gb_simulate_job, integ),
	  .custom = &gb_fc_integrator, .arg = &gb_sim_integrator_rules,
	  .check = gb_sim_check_integrator, .doc = "Default: {\"error\": 1e-6}, an "
	  "error-targeted run. Give a method (with its tolerances or step) to choose it "
	  "yourself; a method field given without a method means dopri5.",
	  .form = "{\"label\":\"Integrator\"}" },
	{ .name = "output", .type = GB_F_OBJECT, .sub = gb_sim_output_rows,
	  .flags = GB_FD_ABSENT_EMPTY, .doc = "What the result holds besides the section.",
	  .form = "{\"inline\":true}" },
	{ .name = NULL }
};

int gb_simulate_job_parse(const json_t *root, gb_simulate_job *sj, gb_problem *p)
{
	gb_fctx c = { .root = root, .spec = sj };

	memset(sj, 0, sizeof *sj);
	if (gb_desc_parse(gb_simulate_rows, root, "", &c, p))
		return -1;
	sj->period = c.T;
	return 0;
}

