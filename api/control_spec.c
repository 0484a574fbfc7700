/*
 * control_spec.c: the spec of the control job (issue 13, CONTROL.md): the strategy and
 * its parameters, the timeline of the runs, the delayed-feedback target, the scan, and
 * the refusals where the method cannot deliver. Its fields: gb_control_rows
 * (`gimbal fields control`); the runs, the target analysis and the judgement:
 * api/control.c.
 *
 * Timeline (every run, uncontrolled and controlled, from `initial` at tau = 0):
 *
 *     0 ........ t_on = strategy.t_on_periods T ........ t_on + periods T
 *     uncontrolled (both runs the same)  | control on (the controlled run)
 *                                        | transient_periods | measured window
 *
 * The measured window (the last periods - transient_periods periods) gives the largest
 * exponent, the effort "over the last periods" and the section points of the judgement.
 *
 * The strategy is one object with a "type" and that type's parameters (a table of
 * rows per type; all types write into the one struct, the rows of the other types are
 * neither read nor written). Its schema is a oneOf with "type" as the discriminator.
 *
 * Refusals (422, with the field to change):
 *   - a delay (delayed_feedback, bang_bang) longer than the controlled run, or reaching
 *     before tau = 0 at switch-on (no output is defined there): periods, t_on_periods;
 *   - square waves (dither, a square torque) whose switches, each a stop of the
 *     integrator, exceed GB_CTL_STOPS_MAX over the job: frequency, periods;
 *   - the work of a scan (values x periods) above GB_CTL_WORK_MAX;
 *   - a target for a strategy other than delayed_feedback; a scan parameter that the
 *     strategy does not have, or a scan end outside that parameter's bounds.
 */
#include "api/control.h"

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "core/control.h"
#include "core/shooting.h"

const char *const gb_ctl_strategy_names[] = {
	"constant_torque", "periodic_torque", "dither", "delayed_feedback", "adaptive",
	"bang_bang", NULL
};
const char *const gb_ctl_component_names[] = { "alpha_dot", "beta", "beta_dot", NULL };
const char *const gb_ctl_channel_names[] = { "beta", "alpha", "x1", "x3", NULL };
const char *const gb_ctl_exp_method_names[] = { "tangent", "two_trajectories", NULL };
const char *const gb_ctl_where_names[] = { "nonlinearity", "torque", NULL };
const char *const gb_ctl_adapt_parameter_names[] = { "gamma", "k1", "k2", NULL };
const char *const gb_ctl_G_names[] = { "linear", "square", "sqrt", "sin", "logistic", NULL };
const char *const gb_ctl_bang_law_names[] = { "relay", "rates", NULL };
/* The parameters a scan may vary (gb_ctl_scan_param order). */
const char *const gb_ctl_scan_names[] = {
	"value", "amplitude", "omega", "phase", "frequency", "gain", "delay_periods",
	"memory", "epsilon", "x_s", "threshold", NULL
};

#define CTL(m) offsetof(gb_ctl_job, m)

/* ---- defaults and checks ------------------------------------------------------------- */

static const gb_model_arg gb_ctl_model_arg = { CTL(torque) };

static double gb_ctl_eta(const gb_fdesc *f, const gb_fctx *c)
{
	(void)f;
	return c->model != NULL ? c->model->eta : 0.12;
}

/* The periods of the whole run: switch-on plus the controlled ones. */
static double gb_ctl_run_periods(const gb_ctl_job *j)
{
	return (double)j->t_on_periods + (double)j->periods;
}

static double gb_ctl_horizon(const gb_fctx *c)
{
	return gb_ctl_run_periods(c->spec) * c->T;
}

/*
 * Default dop853 at rtol 1e-9: the controlled systems are integrated through every
 * switch of a square wave and, with a delay, through the history's interpolant; the
 * exponents' integration error at 1e-9 is far below their statistical error (the
 * lyapunov kind measured 2e-7 per tau at 1e-8).
 */
static const gb_integrator_rules gb_ctl_rules = {
	.allow_error = 0, .default_error = 0, .default_method = &gb_stepper_dop853,
	.default_rtol = 1e-9, .estimate = 0, .horizon = gb_ctl_horizon,
	.horizon_ptr = "/periods",
};

/* The square wave's switches over the job: 2 F per tau unit of the controlled part (a
 * dither), times the runs of a scan. */
static double gb_ctl_stops(const gb_ctl_job *j, double T, double F)
{
	double runs = j->has_scan ? (double)j->scan_count : 1.0;

	return 2.0 * F * (double)j->periods * T * runs;
}

/* The scan's largest value of the parameter (the ends bound it). */
static double gb_ctl_scan_max(const gb_ctl_job *j)
{
	return fmax(j->scan_from, j->scan_to);
}

/* After the whole strategy is read: the rules that tie it to the timeline. */
static int gb_ctl_check_strategy(gb_fctx *c, const gb_fdesc *f, const char *ptr,
				 gb_problem *p)
{
	gb_ctl_job *j = c->spec;
	double d = j->delay_periods;

	(void)f;
	(void)ptr;
	if (j->strategy == GB_CTL_DELAYED || j->strategy == GB_CTL_BANG) {
		if (j->has_scan && j->scan_param == GB_CTL_SP_DELAY)
			d = gb_ctl_scan_max(j);
		if (d > (double)j->periods)
			return gb_problem_set(p, 422, "out-of-range", NULL,
					      j->has_scan && j->scan_param == GB_CTL_SP_DELAY
					      ? "/scan/to" : "/strategy/delay_periods",
					      "the delay tau_d = %.17g T is longer than the "
					      "controlled run (periods = %ld): the control would "
					      "never compare the output with its own delayed copy; "
					      "give periods >= %.0f or a shorter delay", d,
					      j->periods, ceil(d));
		if (d > (double)j->t_on_periods)
			return gb_problem_set(p, 422, "out-of-range", NULL,
					      "/strategy/t_on_periods",
					      "at switch-on the delayed output y(t_on - tau_d) lies "
					      "before tau = 0, where no output is defined: give "
					      "t_on_periods >= %.0f (tau_d = %.17g T)", ceil(d), d);
	}
	if (j->strategy == GB_CTL_BANG && j->output == 1)
		return gb_problem_set(p, 422, "out-of-range", NULL, "/strategy/output",
				      "the bang-bang law sets the rate of its output: give "
				      "alpha_dot or beta_dot (beta's rate is beta_dot, which the "
				      "control does not set directly)");
	if (j->strategy == GB_CTL_BANG && j->law == 1 &&
	    !((j->output == 0 && (j->channel == 1 || j->channel == 2)) ||
	      (j->output == 2 && (j->channel == 0 || j->channel == 3))))
		return gb_problem_set(p, 422, "invalid-combination", NULL, "/strategy/channel",
				      "law rates cancels the output's rate through the channel, "
				      "so the channel must reach %s everywhere: give channel %s "
				      "(or law relay, which acts on any channel)",
				      gb_ctl_component_names[j->output], j->output == 0 ?
				      "alpha or x1" : "beta or x3");
	if (j->torque.kind == GB_TORQUE_SQUARE) {
		/* model.torque's switches: in every run, the uncontrolled one too */
		double runs = (j->has_scan ? (double)j->scan_count : 1.0) + 1.0;
		double stops = 2.0 * j->torque.frequency * gb_ctl_run_periods(j) * c->T * runs;

		if (stops > GB_CTL_STOPS_MAX)
			return gb_problem_set(p, 422, "out-of-range", NULL, "/model/torque/frequency",
					      "a square torque of frequency %.17g switches %.3g times "
					      "over the job's %.0f runs, each switch a stop of the "
					      "integrator, more than the %g one job may make: give a "
					      "frequency <= %.4g, or fewer periods", j->torque.frequency,
					      stops, runs, GB_CTL_STOPS_MAX,
					      GB_CTL_STOPS_MAX / (stops / j->torque.frequency));
	}
	if (j->strategy == GB_CTL_ADAPTIVE && j->torque.kind == GB_TORQUE_SQUARE) {
		/* the fixed-mu* check restarts the system at tau = 0 from the run's end, with
		 * the torque shifted: a square wave only where a whole cycle ends there */
		double n = (gb_ctl_run_periods(j) * c->T - j->torque.t_on) * j->torque.frequency;

		if (n > 0 && fabs(n - nearbyint(n)) > 1e-9 * n)
			return gb_problem_set(p, 422, "invalid-combination", NULL,
					      "/model/torque/frequency",
					      "adaptive control checks the uncontrolled system at "
					      "fixed mu* from the run's end, restarted there, which "
					      "needs the square torque to end a whole cycle at tau = "
					      "(t_on_periods + periods) T (it has %.17g cycles by "
					      "then): give a frequency of whole cycles per T, or a "
					      "periodic torque", n);
	}
	if (j->strategy == GB_CTL_DITHER) {
		double F = j->has_scan && j->scan_param == GB_CTL_SP_FREQUENCY ?
			   gb_ctl_scan_max(j) : j->frequency;
		double stops = gb_ctl_stops(j, c->T, F);

		if (stops > GB_CTL_STOPS_MAX) {
			double fmaxv = GB_CTL_STOPS_MAX / (stops / F);

			return gb_problem_set(p, 422, "out-of-range", NULL,
					      j->has_scan && j->scan_param == GB_CTL_SP_FREQUENCY
					      ? "/scan/to" : "/strategy/frequency",
					      "a square wave of frequency %.17g switches %.3g times "
					      "over the job, each switch a stop of the integrator, "
					      "more than the %g one job may make: give a frequency "
					      "<= %.4g, or fewer periods (at this frequency the "
					      "dithered system is already its average cos(A) sin x "
					      "to within the dither's period)", F, stops,
					      GB_CTL_STOPS_MAX, fmaxv);
		}
	}
	return 0;
}

/* ---- the strategy rows --------------------------------------------------------------- */

#define ROW_TYPE \
	{ .name = "type", .type = GB_F_ENUM, .off = CTL(strategy), \
	  .names = gb_ctl_strategy_names, .flags = GB_FD_REQUIRED, .doc = "The strategy." }
#define ROW_T_ON \
	{ .name = "t_on_periods", .type = GB_F_INTEGER, .off = CTL(t_on_periods), \
	  .flags = GB_FD_MIN | GB_FD_MAX, .lo = 0, .hi = 100000, .dflt = 100, \
	  .doc = "Switch-on time in forcing periods from tau = 0: until then the " \
	  "controlled run is the uncontrolled one (on its attractor).", \
	  .form = "{\"group\":\"Strategy\"}" }
#define ROW_NUM(name_, member, flags_, lo_, hi_, dflt_, doc_) \
	{ .name = name_, .type = GB_F_NUMBER, .off = CTL(member), \
	  .flags = (flags_), .lo = (lo_), .hi = (hi_), .dflt = (dflt_), .doc = (doc_), \
	  .form = "{\"group\":\"Strategy\"}" }
#define BOUNDED (GB_FD_MIN | GB_FD_MAX)
#define ROW_ENUM(name_, member, names_, dflt_, doc_) \
	{ .name = name_, .type = GB_F_ENUM, .off = CTL(member), .names = (names_), \
	  .dflt = (dflt_), .doc = (doc_), .form = "{\"group\":\"Strategy\"}" }
#define ROW_END { .name = NULL }

static const gb_fdesc gb_ctl_rows_constant[] = {
	ROW_TYPE,
	ROW_NUM("value", value, BOUNDED, -GB_CTL_TORQUE_MAX, GB_CTL_TORQUE_MAX, 0.1,
		"The constant torque m = value (section 8's gamma2; MODEL.md's m: it enters "
		"the beta equation as - J11 m)."),
	ROW_T_ON, ROW_END
};

static const gb_fdesc gb_ctl_rows_periodic[] = {
	ROW_TYPE,
	ROW_NUM("amplitude", amplitude, BOUNDED, 0, GB_CTL_TORQUE_MAX, 0.05,
		"m = amplitude sin(omega tau + phase) (section 9's gamma2)."),
	{ .name = "omega", .type = GB_F_NUMBER, .off = CTL(omega),
	  .flags = BOUNDED | GB_FD_MIN_OPEN, .lo = 0, .hi = 1000, .dflt_rule = gb_ctl_eta,
	  .dflt_doc = "eta (Omega = eta, Fig 19a)", .doc = "Angular frequency Omega of the "
	  "torque.", .form = "{\"group\":\"Strategy\",\"placeholder\":\"eta\"}" },
	ROW_NUM("phase", phase, BOUNDED, -1000, 1000, 0, "Phase (rad)."),
	ROW_T_ON, ROW_END
};

static const gb_fdesc gb_ctl_rows_dither[] = {
	ROW_TYPE,
	ROW_NUM("amplitude", amplitude, BOUNDED, 0, GB_CTL_TORQUE_MAX, 0.2,
		"Amplitude A of the square wave (the paper's 0.2): inside the nonlinearity "
		"sin(beta + d(tau)) in rad, as a torque in the units of m."),
	ROW_NUM("frequency", frequency, BOUNDED | GB_FD_MIN_OPEN, 0, 1e6, 20,
		"Cycles per tau unit (the paper's 2000 is ambiguous in its unit). Each "
		"half-cycle is a stop of the integrator: 2 frequency periods T stops at most "
		"2e7 over the job."),
	ROW_ENUM("where", where, gb_ctl_where_names, 0, "nonlinearity: the dither inside "
		 "the nonlinearity, sin(beta) -> sin(beta + d(tau)), which averages to cos(A) "
		 "sin(beta) at high frequency; torque: an additive square torque m = d(tau)."),
	{ .name = "averaged", .type = GB_F_BOOL, .off = CTL(averaged), .dflt = 0,
	  .flags = GB_FD_OMIT_DEFAULT, .doc = "true: the averaged system instead (where "
	  "nonlinearity: J11 g cos(A) sin(beta); the reference the dithered system tends "
	  "to at high frequency).", .form = "{\"group\":\"Strategy\"}" },
	ROW_T_ON, ROW_END
};

static const gb_fdesc gb_ctl_rows_delayed[] = {
	ROW_TYPE,
	ROW_NUM("gain", gain, BOUNDED, -GB_CTL_GAIN_MAX, GB_CTL_GAIN_MAX, 0.2,
		"K of F = K [y(tau - tau_d) - y(tau)] + R F(tau - tau_d) (Pyragas; with "
		"memory R the extended form of Socolar, Sukow and Gauthier)."),
	ROW_NUM("delay_periods", delay_periods, BOUNDED | GB_FD_MIN_OPEN, 0, 1000, 1,
		"tau_d / T: q for a period-q target (then F vanishes on it). At most periods "
		"and at most t_on_periods."),
	ROW_NUM("memory", memory, BOUNDED, 0, GB_CONTROL_MEMORY_MAX, 0,
		"R of the extended form (0: Pyragas's), at most 0.9 (the core sums the "
		"unrolled series, cut where R^k < 1e-16, within 400 terms)."),
	ROW_ENUM("output", output, gb_ctl_component_names, 2, "The output y fed back."),
	ROW_ENUM("channel", channel, gb_ctl_channel_names, 0, "Where F acts: beta: a "
		 "torque on the beta axis (v += J11 F, so F = -m); alpha: a torque on the "
		 "alpha axis (u += J11 F); x1, x3: added to x1' or x3' directly."),
	ROW_T_ON, ROW_END
};

static const gb_fdesc gb_ctl_rows_adaptive[] = {
	ROW_TYPE,
	ROW_ENUM("parameter", adapt_parameter, gb_ctl_adapt_parameter_names, 0,
		 "The model parameter mu adapted: mu' = epsilon G(x - x_s), from the model's "
		 "value at switch-on."),
	ROW_NUM("epsilon", epsilon, BOUNDED, -100, 100, 0.01, "Stiffness epsilon of the "
		"control (its sign decides the direction of the adaptation)."),
	ROW_ENUM("G", G, gb_ctl_G_names, 0, "G(y) with y = x - x_s: linear y, square "
		 "y^2, sqrt |y|^(1/2) sgn y, sin y, logistic y (1 - y) (the paper's "
		 "choices)."),
	ROW_NUM("x_s", x_s, BOUNDED, -GB_MODEL_VALUE_MAX, GB_MODEL_VALUE_MAX, 0,
		"The desired value x_s of the output component: its value at the section "
		"times (sampled) or its mean over a forcing period (continuous)."),
	ROW_ENUM("output", output, gb_ctl_component_names, 1, "The component x of the "
		 "error x - x_s."),
	{ .name = "sampled", .type = GB_F_BOOL, .off = CTL(sampled), .dflt = 0,
	  .doc = "true: the discrete law, mu += T epsilon G(x(nT) - x_s) at each section "
	  "time (mu constant on each period); false: the continuous law on the period's "
	  "mean, mu' = epsilon G(xbar_n - x_s) on [nT, (n+1)T], xbar_n the mean of x over "
	  "the period before nT (no error before the first period is complete; for beta the "
	  "error is taken modulo 2 pi into [-pi, pi]). mu is continuous and settles where "
	  "the orbit reached has mean x_s. The mean of alpha_dot vanishes on every periodic "
	  "orbit when k1 > 0 (dp/dtau = -k1 alpha_dot), and that of beta_dot is 2 pi "
	  "times the turns of beta per period over T: target beta with this law.",
	  .form = "{\"group\":\"Strategy\"}" },
	ROW_T_ON, ROW_END
};

static const gb_fdesc gb_ctl_rows_bang[] = {
	ROW_TYPE,
	{ .name = "law", .type = GB_F_ENUM, .off = CTL(law), .names = gb_ctl_bang_law_names,
	  .dflt = 0, .flags = GB_FD_OMIT_DEFAULT, .doc = "What u is while the relay is on "
	  "(e = y(tau) - y(tau - tau_d)): relay: the plain relay u = -K sgn(e) on the "
	  "channel; rates: the paper's law after its eq. (24), V = e^2 made to decrease: u "
	  "cancels the mismatch of the rates, u = [y'(tau - tau_d) - f_y(x) - K sgn(e)] / "
	  "g_y (f_y the output's rate without control, g_y its rate per unit u), so that e' "
	  "= -K sgn(e) and V' = -2 K |e| (the paper's derivation; its printed u = +-K (F1 - "
	  "x1'(t - T)) does not fix the sign of e'); it needs a channel that "
	  "reaches the output's rate (alpha_dot with alpha or x1, beta_dot with beta or x3). "
	  "u then depends on the history's rate, a neutral delay equation: no exponent "
	  "(null, with the reason), judged by |e| and the switching fraction; a relay that "
	  "chatters fails the job with the reason.", .form = "{\"group\":\"Strategy\"}" },
	ROW_NUM("gain", gain, BOUNDED, -GB_CTL_GAIN_MAX, GB_CTL_GAIN_MAX, 0.5,
		"K: with law relay the size of u = -K sgn(e) while the relay is on; with law "
		"rates the rate e' = -K sgn(e) at which e is driven into the dead zone."),
	ROW_NUM("threshold", threshold, BOUNDED | GB_FD_MIN_OPEN, 0, 1000, 0.05, "delta, "
		"the dead zone of the relay: it switches on when |e| rises to delta."),
	ROW_NUM("release", release, BOUNDED | GB_FD_MIN_OPEN | GB_FD_MAX_OPEN, 0, 1, 0.5,
		"The relay switches off when |e| falls to release delta (hysteresis: a relay "
		"on a dead zone without it chatters in a sliding mode)."),
	ROW_NUM("delay_periods", delay_periods, BOUNDED | GB_FD_MIN_OPEN, 0, 1000, 1,
		"tau_d / T (the paper's e = x(tau) - x(tau - T)). At most periods and at "
		"most t_on_periods."),
	ROW_ENUM("output", output, gb_ctl_component_names, 0, "The component y of e (the "
		 "paper's x1): alpha_dot or beta_dot, a rate the control reaches."),
	ROW_ENUM("channel", channel, gb_ctl_channel_names, 2, "Where u acts: x1: added "
		 "to x1' (the paper's x1' = F1 + u); x3: to x3'; beta, alpha: a torque on "
		 "that axis."),
	ROW_T_ON, ROW_END
};

/* Rows per strategy type (gb_ctl_strategy order). */
static const gb_fdesc *const gb_ctl_type_rows[GB_CTL_NSTRATEGIES] = {
	gb_ctl_rows_constant, gb_ctl_rows_periodic, gb_ctl_rows_dither, gb_ctl_rows_delayed,
	gb_ctl_rows_adaptive, gb_ctl_rows_bang
};

/* The scan parameters of each type, GB_CTL_SP_NONE-terminated. */
static const int gb_ctl_type_scans[GB_CTL_NSTRATEGIES][4] = {
	{ GB_CTL_SP_VALUE, GB_CTL_SP_NONE },
	{ GB_CTL_SP_AMPLITUDE, GB_CTL_SP_OMEGA, GB_CTL_SP_PHASE, GB_CTL_SP_NONE },
	{ GB_CTL_SP_AMPLITUDE, GB_CTL_SP_FREQUENCY, GB_CTL_SP_NONE },
	{ GB_CTL_SP_GAIN, GB_CTL_SP_DELAY, GB_CTL_SP_MEMORY, GB_CTL_SP_NONE },
	{ GB_CTL_SP_EPSILON, GB_CTL_SP_XS, GB_CTL_SP_NONE },
	{ GB_CTL_SP_GAIN, GB_CTL_SP_THRESHOLD, GB_CTL_SP_DELAY, GB_CTL_SP_NONE },
};

const gb_fdesc *gb_ctl_strategy_rows(int type)
{
	return gb_ctl_type_rows[type];
}

double *gb_ctl_scan_member(gb_ctl_job *j, int sp)
{
	switch (sp) {
	case GB_CTL_SP_VALUE: return &j->value;
	case GB_CTL_SP_AMPLITUDE: return &j->amplitude;
	case GB_CTL_SP_OMEGA: return &j->omega;
	case GB_CTL_SP_PHASE: return &j->phase;
	case GB_CTL_SP_FREQUENCY: return &j->frequency;
	case GB_CTL_SP_GAIN: return &j->gain;
	case GB_CTL_SP_DELAY: return &j->delay_periods;
	case GB_CTL_SP_MEMORY: return &j->memory;
	case GB_CTL_SP_EPSILON: return &j->epsilon;
	case GB_CTL_SP_XS: return &j->x_s;
	case GB_CTL_SP_THRESHOLD: return &j->threshold;
	default: return NULL;
	}
}

/* The row of the strategy's table for scan parameter sp (NULL: the type has none). */
static const gb_fdesc *gb_ctl_scan_row(int type, int sp)
{
	const gb_fdesc *f;
	int k;

	for (k = 0; gb_ctl_type_scans[type][k] != GB_CTL_SP_NONE; k++)
		if (gb_ctl_type_scans[type][k] == sp)
			break;
	if (gb_ctl_type_scans[type][k] == GB_CTL_SP_NONE)
		return NULL;
	for (f = gb_ctl_type_rows[type]; f->name != NULL; f++)
		if (strcmp(f->name, gb_ctl_scan_names[sp]) == 0)
			return f;
	return NULL;
}

/* "strategy": {"type": ..., its parameters}; required. */
static int gb_fc_strategy_parse(const json_t *root, const char *base, const gb_fdesc *f,
				gb_fctx *c, gb_problem *p)
{
	gb_ctl_job *j = c->spec;
	const json_t *obj = json_object_get(root, "strategy"), *t;
	size_t i;

	(void)base;
	(void)f;
	if (!json_is_object(obj))
		return gb_problem_set(p, 422, "invalid-type", NULL, "/strategy",
				      "/strategy must be an object {\"type\": ..., its "
				      "parameters}, not %s", gb_json_type_name(obj));
	t = json_object_get(obj, "type");
	if (t == NULL)
		return gb_problem_set(p, 422, "missing-field", NULL, "/strategy/type",
				      "/strategy/type is required (constant_torque, "
				      "periodic_torque, dither, delayed_feedback, adaptive, "
				      "bang_bang)");
	if (!json_is_string(t))
		return gb_problem_set(p, 422, "invalid-type", NULL, "/strategy/type",
				      "/strategy/type must be a string, not %s",
				      gb_json_type_name(t));
	for (i = 0; gb_ctl_strategy_names[i] != NULL; i++)
		if (strcmp(json_string_value(t), gb_ctl_strategy_names[i]) == 0)
			break;
	if (gb_ctl_strategy_names[i] == NULL)
		return gb_problem_set(p, 422, "out-of-range", NULL, "/strategy/type",
				      "unknown strategy \"%.60s\" (available: constant_torque, "
				      "periodic_torque, dither, delayed_feedback, adaptive, "
				      "bang_bang)", json_string_value(t));
	j->strategy = (int)i;
	return gb_desc_parse(gb_ctl_type_rows[i], obj, "/strategy", c, p);
}

static int gb_fc_strategy_canonical(const gb_fdesc *f, const void *spec, gb_strbuf *b)
{
	const gb_ctl_job *j = spec;

	(void)f;
	gb_desc_canonical(gb_ctl_type_rows[j->strategy], NULL, spec, b);
	return 1;
}

static json_t *gb_fc_strategy_schema(const gb_fdesc *f)
{
	json_t *one = json_array(), *map = json_object(), *s = NULL;
	size_t i;

	(void)f;
	if (one == NULL || map == NULL)
		goto fail;
	for (i = 0; i < GB_CTL_NSTRATEGIES; i++) {
		const char *name = gb_ctl_strategy_names[i];
		json_t *alt = gb_desc_schema(gb_ctl_type_rows[i], NULL, NULL);
		json_t *props = json_object_get(alt, "properties");

		if (alt == NULL || json_array_append_new(one, alt) != 0 ||
		    json_object_set_new(props, "type", json_pack("{s:s,s:[s]}", "type",
					"string", "enum", name)) != 0)
			goto fail;
		(void)map;
	}
	json_decref(map);
	s = json_pack("{s:o,s:{s:s}}", "oneOf", one, "discriminator", "propertyName", "type");
	return s;
fail:
	json_decref(one);
	json_decref(map);
	return NULL;
}

static const gb_fcustom gb_fc_strategy = { gb_fc_strategy_parse, gb_fc_strategy_canonical,
					   gb_fc_strategy_schema };

/* ---- target ----------------------------------------------------------------------------- */

/* "guess": an optional state (absent: the uncontrolled run's state at switch-on). */
static int gb_fc_guess_parse(const json_t *obj, const char *base, const gb_fdesc *f,
			     gb_fctx *c, gb_problem *p)
{
	gb_ctl_job *j = c->spec;
	const json_t *v = json_object_get(obj, "guess");
	gb_error err = {0};
	char ptr[64];
	size_t i;

	(void)f;
	j->has_guess = v != NULL;
	if (v == NULL)
		return 0;
	snprintf(ptr, sizeof ptr, "%s/guess", base);
	if (!json_is_array(v) || json_array_size(v) != 3)
		return gb_problem_set(p, 422, "invalid-type", NULL, ptr, "%s must be an array "
				      "of 3 numbers (alpha_dot, beta, beta_dot) at a section "
				      "time", ptr);
	for (i = 0; i < 3; i++) {
		char ip[80];

		gb_pointer_index(ip, sizeof ip, ptr, i);
		if (gb_field_number(json_array_get(v, i), ip, &j->guess[i], p))
			return -1;
	}
	if (gb_model_check_state(c->model, j->guess, ptr + 1, &err) != GB_OK) {
		char ep[sizeof err.field + 1];

		snprintf(ep, sizeof ep, "/%s", err.field);
		return gb_problem_set(p, 422, "out-of-range", NULL, ep, "%s", err.msg);
	}
	return 0;
}

static int gb_fc_guess_canonical(const gb_fdesc *f, const void *spec, gb_strbuf *b)
{
	const gb_ctl_job *j = spec;
	int i;

	(void)f;
	if (!j->has_guess)
		return 0;
	gb_strbuf_add(b, "[");
	for (i = 0; i < 3; i++) {
		if (i)
			gb_strbuf_add(b, ",");
		gb_strbuf_add_double(b, j->guess[i]);
	}
	gb_strbuf_add(b, "]");
	return 1;
}

static json_t *gb_fc_guess_schema(const gb_fdesc *f)
{
	(void)f;
	return json_pack("{s:[{s:s}]}", "allOf", "$ref", "#/components/schemas/State");
}

static const gb_fcustom gb_fc_guess = { gb_fc_guess_parse, gb_fc_guess_canonical,
					gb_fc_guess_schema };

/* from_job: replaced by api/job.c (gb_job_control_target) before the rows are read. */
static int gb_fc_none_parse(const json_t *obj, const char *base, const gb_fdesc *f,
			    gb_fctx *c, gb_problem *p)
{
	(void)obj, (void)base, (void)f, (void)c, (void)p;
	return 0;
}

static int gb_fc_none_canonical(const gb_fdesc *f, const void *spec, gb_strbuf *b)
{
	(void)f, (void)spec, (void)b;
	return 0;
}

static json_t *gb_fc_job_id_schema(const gb_fdesc *f)
{
	(void)f;
	return json_pack("{s:s,s:s}", "type", "string", "pattern", "^[0-9a-f]{64}$");
}

static const gb_fcustom gb_fc_from_job = { gb_fc_none_parse, gb_fc_none_canonical,
					   gb_fc_job_id_schema };

static int gb_ctl_check_target(gb_fctx *c, const gb_fdesc *f, const char *ptr,
			       gb_problem *p)
{
	gb_ctl_job *j = c->spec;

	(void)f;
	if (j->has_target && j->strategy != GB_CTL_DELAYED)
		return gb_problem_set(p, 422, "invalid-combination", NULL, ptr, "a target is "
				      "the unstable orbit that delayed feedback stabilises: "
				      "strategy %s takes none", gb_ctl_strategy_names[j->strategy]);
	if (!j->has_target) {   /* the defaults, for the delayed feedback's analysis */
		j->target_q = 1;
		j->target_tol = 1e-10;
		j->target_max_iter = 50;
	}
	return 0;
}

static const gb_fdesc gb_ctl_target_rows[] = {
	{ .name = "guess", .type = GB_F_CUSTOM, .custom = &gb_fc_guess,
	  .doc = "Start of Newton's method on the q-th stroboscopic map (a state at a "
	  "section time); absent: the uncontrolled run's state at switch-on (a point of "
	  "its attractor).", .form = "{\"placeholder\":\"state at switch-on\"}" },
	{ .name = "q", .type = GB_F_INTEGER, .off = CTL(target_q),
	  .flags = GB_FD_MIN | GB_FD_MAX | GB_FD_AS_INT, .lo = 1, .hi = GB_SHOOTING_Q_MAX,
	  .dflt = 1, .doc = "The target's period, q T (delay_periods = q makes the control "
	  "vanish on it)." },
	{ .name = "winding", .type = GB_F_INTEGER, .off = CTL(target_winding),
	  .flags = GB_FD_OPTIONAL | GB_FD_MIN | GB_FD_MAX, .lo = -1000, .hi = 1000,
	  .given_off = CTL(target_winding_given), .doc = "Turns of beta per q T; absent: "
	  "inferred from the guess's first image." },
	{ .name = "tol", .type = GB_F_NUMBER, .off = CTL(target_tol),
	  .flags = GB_FD_MIN | GB_FD_MAX, .lo = 1e-14, .hi = 1e-3, .dflt = 1e-10,
	  .doc = "Newton tolerance on the step (max-norm)." },
	{ .name = "max_iter", .type = GB_F_INTEGER, .off = CTL(target_max_iter),
	  .flags = GB_FD_MIN | GB_FD_MAX | GB_FD_AS_INT, .lo = 1, .hi = GB_SHOOTING_ITER_MAX,
	  .dflt = 50, .doc = "Newton iterations at most." },
	{ .name = "from_job", .type = GB_F_CUSTOM, .custom = &gb_fc_from_job,
	  .flags = GB_FD_NO_CANON, .doc = "An earlier ihb job's id: its first section "
	  "point, q and winding become guess, q and winding (the canonical spec holds the "
	  "numbers). Not with guess.", .form = "{\"hint\":\"id of an earlier ihb job\"}" },
	ROW_END
};

/* ---- scan --------------------------------------------------------------------------------- */

static int gb_ctl_check_scan(gb_fctx *c, const gb_fdesc *f, const char *ptr, gb_problem *p)
{
	gb_ctl_job *j = c->spec;
	const gb_fdesc *row;
	double work;
	int k;

	(void)f;
	(void)ptr;
	if (!j->has_scan)
		return 0;
	row = gb_ctl_scan_row(j->strategy, j->scan_param);
	if (row == NULL) {
		char list[160] = "";
		size_t n = 0;

		for (k = 0; gb_ctl_type_scans[j->strategy][k] != GB_CTL_SP_NONE; k++)
			n += (size_t)snprintf(list + n, sizeof list - n, "%s%s", k ? ", " : "",
					      gb_ctl_scan_names[gb_ctl_type_scans[j->strategy][k]]);
		return gb_problem_set(p, 422, "out-of-range", NULL, "/scan/parameter",
				      "strategy %s has no parameter %s to scan (it has: %s)",
				      gb_ctl_strategy_names[j->strategy],
				      gb_ctl_scan_names[j->scan_param], list);
	}
	if (!(j->scan_from < j->scan_to))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/scan/to",
				      "to = %.17g must be above from = %.17g", j->scan_to,
				      j->scan_from);
	if (gb_desc_check_bounds(row, j->scan_from, "/scan/from", p) ||
	    gb_desc_check_bounds(row, j->scan_to, "/scan/to", p))
		return -1;
	work = (double)(j->scan_count + 1) * gb_ctl_run_periods(j);
	if (work > GB_CTL_WORK_MAX)
		return gb_problem_set(p, 422, "out-of-range", NULL, "/scan/count",
				      "%ld scan values (and the uncontrolled run) x %.0f periods "
				      "is more than the %g periods one job may integrate",
				      j->scan_count, gb_ctl_run_periods(j), GB_CTL_WORK_MAX);
	return 0;
}

static const gb_fdesc gb_ctl_scan_rows[] = {
	{ .name = "parameter", .type = GB_F_ENUM, .off = CTL(scan_param),
	  .names = gb_ctl_scan_names, .flags = GB_FD_REQUIRED, .doc = "The strategy's "
	  "parameter scanned (one of its fields).", .form = "{\"group\":\"Scan\"}" },
	{ .name = "from", .type = GB_F_NUMBER, .off = CTL(scan_from), .flags = GB_FD_REQUIRED,
	  .doc = "First value, within the parameter's bounds.", .form = "{\"group\":\"Scan\"}" },
	{ .name = "to", .type = GB_F_NUMBER, .off = CTL(scan_to), .flags = GB_FD_REQUIRED,
	  .doc = "Last value (included), above from.", .form = "{\"group\":\"Scan\"}" },
	{ .name = "count", .type = GB_F_INTEGER, .off = CTL(scan_count),
	  .flags = GB_FD_MIN | GB_FD_MAX, .lo = 2, .hi = GB_CTL_SCAN_MAX, .dflt = 21,
	  .doc = "Evenly spaced values, both ends included; each a task of its own.",
	  .form = "{\"group\":\"Scan\"}" },
	ROW_END
};

/* ---- the job ----------------------------------------------------------------------------- */

static int gb_ctl_check_periods(gb_fctx *c, const gb_fdesc *f, const char *ptr,
				gb_problem *p)
{
	gb_ctl_job *j = c->spec;

	(void)f;
	if (j->transient_periods >= j->periods)
		return gb_problem_set(p, 422, "out-of-range", NULL, ptr, "transient_periods = "
				      "%ld must be below periods = %ld: the measured window is "
				      "the last periods - transient_periods", j->transient_periods,
				      j->periods);
	return 0;
}

static int gb_ctl_check_output(gb_fctx *c, const gb_fdesc *f, const char *ptr,
			       gb_problem *p)
{
	gb_ctl_job *j = c->spec;

	(void)f;
	(void)ptr;
	if (j->section_points > j->periods - j->transient_periods)
		j->section_points = j->periods - j->transient_periods;
	return 0;
}

static const gb_fdesc gb_ctl_output_rows[] = {
	{ .name = "max_points", .type = GB_F_INTEGER, .off = CTL(max_points),
	  .flags = GB_FD_MIN | GB_FD_MAX, .lo = 2, .hi = 20000, .dflt = 1000,
	  .doc = "Samples of each run's time history and of the control signal, evenly "
	  "spaced over the whole run (single mode).", .form = "{\"group\":\"Output\"}" },
	{ .name = "section_points", .type = GB_F_INTEGER, .off = CTL(section_points),
	  .flags = GB_FD_MIN | GB_FD_MAX, .lo = 1, .hi = 100000, .dflt = 100,
	  .check = gb_ctl_check_output, .doc = "The last section points of each run "
	  "(at most the measured window's periods).", .form = "{\"group\":\"Output\"}" },
	ROW_END
};

/* After the integrator: the methods with a dense output (the delay's history). */
static int gb_ctl_check_integ(gb_fctx *c, const gb_fdesc *f, const char *ptr,
			      gb_problem *p)
{
	const gb_ctl_job *j = c->spec;
	const gb_stepper_type *m = j->integ.method;

	(void)f;
	(void)ptr;
	if (m != &gb_stepper_dop853 && m != &gb_stepper_dopri5)
		return gb_problem_set(p, 422, "out-of-range", NULL, "/integrator/method",
				      "control jobs integrate with dop853 or dopri5 (the "
				      "delay's history is their dense output), not %s", m->name);
	return 0;
}

static const double gb_ctl_initial[3] = { 1.0, 3.0, 0.0 };

const gb_fdesc gb_control_rows[] = {
	{ .name = "kind", .type = GB_F_KIND },
	{ .name = "model", .type = GB_F_CUSTOM, .off = CTL(model), .custom = &gb_fc_model,
	  .arg = &gb_ctl_model_arg },
	{ .name = "initial", .type = GB_F_STATE, .off = CTL(initial),
	  .dflt_state = gb_ctl_initial, .doc = "The state at tau = 0 of both runs.",
	  .form = "{\"group\":\"Runs\"}" },
	{ .name = "periods", .type = GB_F_INTEGER, .off = CTL(periods),
	  .flags = GB_FD_MIN | GB_FD_MAX, .lo = 2, .hi = 100000, .dflt = 300,
	  .doc = "Forcing periods after switch-on.", .form = "{\"group\":\"Runs\"}" },
	{ .name = "transient_periods", .type = GB_F_INTEGER, .off = CTL(transient_periods),
	  .flags = GB_FD_MIN | GB_FD_MAX, .lo = 0, .hi = 100000, .dflt = 100,
	  .check = gb_ctl_check_periods, .doc = "Of the periods after switch-on, the "
	  "first ones left to settle: the exponent, the effort over the last periods and "
	  "the judgement's section points come from the rest.",
	  .form = "{\"group\":\"Runs\"}" },
	{ .name = "exponent", .type = GB_F_BOOL, .off = CTL(exponent), .dflt = 1,
	  .doc = "The largest Lyapunov exponent of each run over the measured window (for "
	  "the delay systems the exponent of the delay system itself, from a perturbed "
	  "history; bang_bang: the relay's switch times depend on the state, so the "
	  "tangent jumps by the saltation at each switch, and the second trajectory of "
	  "two_trajectories has its own relay; bang_bang with law rates: none, null with "
	  "the reason in exponent_why). false: judged by the section points and the effort "
	  "alone.",
	  .form = "{\"group\":\"Runs\"}" },
	{ .name = "exponent_method", .type = GB_F_ENUM, .off = CTL(exp_method),
	  .names = gb_ctl_exp_method_names, .dflt = 0, .flags = GB_FD_OMIT_DEFAULT,
	  .doc = "tangent: the linearised controlled system (for a delay system with its "
	  "own history, the segment renormalised); two_trajectories: a second trajectory "
	  "1e-8 away in lockstep, renormalised (the independent method).",
	  .form = "{\"group\":\"Runs\",\"more\":true}" },
	{ .name = "scan", .type = GB_F_OBJECT, .sub = gb_ctl_scan_rows,
	  .given_off = CTL(has_scan), .doc = "Scan mode: the largest exponent and the "
	  "effort against one strategy parameter (Figs 18, 19; a gain or delay scan of "
	  "delayed feedback), each value a task.",
	  .form = "{\"label\":\"Scan (Figs 18, 19)\",\"toggle\":true}" },
	{ .name = "strategy", .type = GB_F_CUSTOM, .off = 0, .custom = &gb_fc_strategy,
	  .flags = GB_FD_REQUIRED, .doc = "The control law and its parameters (the "
	  "paper's sections 8-13).", .form = "{\"label\":\"Strategy\"}" },
	{ .name = "target", .type = GB_F_OBJECT, .sub = gb_ctl_target_rows,
	  .given_off = CTL(has_target), .doc = "delayed_feedback only: the unstable "
	  "periodic orbit of the uncontrolled system to stabilise, found by shooting "
	  "(absent: period 1 from the state at switch-on); its Floquet multipliers are "
	  "checked first (the odd-number limitation).",
	  .form = "{\"label\":\"Target orbit\",\"toggle\":true}" },
	{ .name = "output", .type = GB_F_OBJECT, .sub = gb_ctl_output_rows,
	  .flags = GB_FD_ABSENT_EMPTY, .doc = "What the result holds.",
	  .form = "{\"label\":\"Output\"}" },
	{ .name = "integrator", .type = GB_F_CUSTOM, .off = CTL(integ),
	  .custom = &gb_fc_integrator, .arg = &gb_ctl_rules, .check = gb_ctl_check_integ,
	  .doc = "dop853 or dopri5 and its tolerances. Default dop853, rtol 1e-9, atol "
	  "rtol / 100.", .form = "{\"label\":\"Integrator\"}" },
	ROW_END
};

/* The rows above read in this order, then the checks that need all of them. */
int gb_ctl_parse(const json_t *root, void *spec, gb_problem *p)
{
	gb_fctx c = { .root = root, .spec = spec };
	gb_ctl_job *j = spec;
	const json_t *t = json_object_get(root, "target");

	if (gb_desc_parse(gb_control_rows, root, "", &c, p))
		return -1;
	if (gb_ctl_check_target(&c, NULL, "/target", p) || gb_ctl_check_scan(&c, NULL, "", p) ||
	    gb_ctl_check_strategy(&c, NULL, "", p))
		return -1;
	if (json_object_get(t, "from_job") != NULL)  /* not resolved: no store */
		return gb_problem_set(p, 422, "out-of-range", NULL, "/target/from_job",
				      "from_job needs the service's store (POST /v1/jobs, or "
				      "gimbal run without --no-cache); or give the orbit's "
				      "section point as guess, with q");
	if (j->has_scan) {
		long k;

		for (k = 0; k < j->scan_count; k++)
			j->scan_values[k] = k == j->scan_count - 1 ? j->scan_to :
				j->scan_from + (j->scan_to - j->scan_from) * (double)k /
				(double)(j->scan_count - 1);
	}
	return 0;
}
