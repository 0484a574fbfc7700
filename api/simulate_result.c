/*
 * simulate_result.c: run a simulate job and encode its result document, in this order
 * (Jansson 2.14 keeps insertion order, so the text is deterministic given the numbers):
 *
 *   {"kind":"simulate","t":[..],"x":[[x1,x2,x3],..],"poincare":[[..],..],
 *    "poincare_t":[..],"spectrum":{..} (only when output.spectrum was asked for),
 *    "invariants":{"p":{..},"E":{..}},"accuracy":{..},"cost":{..}}
 *
 * Only cost.wall_s differs between two runs of the same job.
 *
 * Two encoders of one document. The job's text comes from gb_simulate_result_text:
 * the arrays (t, x, poincare, poincare_t and the spectrum's f, f_eta, psd: 4 10^6
 * numbers at max_points 10^6) are written straight into the text (encode_text.c), and
 * the small members are built as trees by the same functions as below and spliced in,
 * so a 10^6-point result peaks at the run's arrays plus its 82 MB of text (about
 * 115 MB, `gimbal bench analyses`) where the whole tree took about 460 MB. The tree
 * (gb_simulate_result_encode) stays as the reference the text is tested against byte
 * for byte (tests/api/test_stream.c).
 */
#include "api/desc.h"
#include "api/checkpoint.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* One invariant's drift, as {"initial", "max_abs_drift", "max_rel_drift"}. */
static gb_status gb_sim_enc_drift(json_t *inv, const char *key, const gb_invariant_drift *d,
				  gb_problem *p)
{
	char base[32];
	json_t *o = json_object();
	gb_status rc;

	snprintf(base, sizeof base, "/invariants/%s", key);
	rc = gb_enc_set_new(inv, "/invariants", key, o, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(o, base, "initial", d->initial, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(o, base, "max_abs_drift", d->max_abs, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(o, base, "max_rel_drift", d->max_rel, p);
	return rc;
}

/* Only the invariants that this model conserves; {} when none. */
static gb_status gb_sim_enc_invariants(json_t *doc, const gb_simulate_result *res,
				       gb_problem *p)
{
	json_t *inv = json_object();
	gb_status rc = gb_enc_set_new(doc, "", "invariants", inv, p);

	if (rc == GB_OK && res->p.applies)
		rc = gb_sim_enc_drift(inv, "p", &res->p, p);
	if (rc == GB_OK && res->E.applies)
		rc = gb_sim_enc_drift(inv, "E", &res->E, p);
	return rc;
}

/* obj[key] = an integer count. */
static gb_status gb_sim_enc_count(json_t *obj, const char *base, const char *key,
				  unsigned long n, gb_problem *p)
{
	return gb_enc_set_new(obj, base, key, json_integer((json_int_t)n), p);
}

/* The method's own fields: tolerances (adaptive) or the step (fixed), as used. */
static gb_status gb_sim_enc_method(json_t *acc, const gb_stepper_type *m,
				   const gb_simulate_result *res, gb_problem *p)
{
	gb_status rc;

	if (m->adaptive) {
		rc = gb_enc_set_real(acc, "/accuracy", "rtol", res->ode.rtol, p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(acc, "/accuracy", "atol", res->ode.atol, p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(acc, "/accuracy", "tolerance", res->ode.rtol, p);
		return rc;
	}
	rc = gb_enc_set_real(acc, "/accuracy", "h", res->ode.h, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(acc, "/accuracy", "h_used", res->h_used, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(acc, "/accuracy", "tolerance", json_null(), p);
	return rc;
}

static const char *gb_sim_estimate_kind(const gb_global_error *g)
{
	if (g->done == GB_ESTIMATE_FULL)
		return g->checked
		       ? "global: on every section point of the whole horizon, the difference to "
			 "a companion run at a hundredth of the tolerance (fixed steps: half the "
			 "step, Richardson) plus the companion's difference to a check run of an "
			 "independent method (global.check), times 1.25"
		       : "global: the difference to a companion run at a hundredth of the "
			 "tolerance (fixed steps: half the step, Richardson), on every section "
			 "point of the whole horizon, times 1.25 (not checked: see global)";
	if (g->done == GB_ESTIMATE_PREFIX)
		return g->exponential
		       ? (g->checked
			  ? "global: the difference to a companion run at a hundredth of the "
			    "tolerance plus the companion's difference to a check run of an "
			    "independent method, over the prefix [0, t_prefix], extrapolated to "
			    "t_end at the exponential rate measured over the prefix, times 1.25"
			  : "global: the difference to a companion run at a hundredth of the "
			    "tolerance over the prefix [0, t_prefix], extrapolated to t_end at the "
			    "exponential rate measured over the prefix, times 1.25")
		       : "global: the difference to a companion run at a hundredth of the "
			 "tolerance over the prefix [0, t_prefix], extrapolated linearly to t_end, "
			 "times 1.25";
	return "sum of local error estimates (max norm), not propagated";
}

static const char *const gb_sim_horizon_bases[] = {
	[GB_HORIZON_AT] = "measured", [GB_HORIZON_BEFORE] = "at_most",
	[GB_HORIZON_EXTRAPOLATED] = "extrapolated",
};

/* accuracy.global.check: the check run, when made. */
static gb_status gb_sim_enc_check(json_t *o, const gb_global_error *g, gb_problem *p)
{
	const char *b = "/accuracy/global/check";
	json_t *c = json_object();
	gb_status rc = gb_enc_set_new(o, "/accuracy/global", "check", c, p);

	if (rc == GB_OK)
		rc = gb_enc_set_new(c, b, "method", json_string(g->check_method->name), p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(c, b, "rtol", g->check_rtol, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(c, b, "difference", g->check, p);
	return rc;
}

/* accuracy.global: how the global estimate was made, and the predictability horizon. */
static gb_status gb_sim_enc_global(json_t *acc, const gb_simulate_job *sj,
				   const gb_simulate_result *res, gb_problem *p)
{
	const gb_global_error *g = &res->global;
	const char *b = "/accuracy/global";
	json_t *o = json_object();
	gb_status rc = gb_enc_set_new(acc, "/accuracy", "global", o, p);
	int beyond = (isfinite(g->horizon) && g->horizon <= sj->spec.t_end) ||
		     g->prefix > GB_HORIZON_ERROR;

	if (rc == GB_OK)
		rc = gb_enc_set_new(o, b, "extent", json_string(g->done == GB_ESTIMATE_FULL
			? "full" : "prefix"), p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(o, b, "measured", g->prefix, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(o, b, "companion_difference", g->companion, p);
	if (rc == GB_OK && g->checked)
		rc = gb_sim_enc_check(o, g, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(o, b, "t_prefix", g->t_prefix, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, b, "extrapolation", json_string(
			g->done == GB_ESTIMATE_FULL || g->t_prefix >= sj->spec.t_end ? "none"
			: g->exponential ? "exponential" : "linear"), p);
	if (rc == GB_OK && g->exponential)
		rc = gb_enc_set_real(o, b, "growth_rate", g->rate, p);
	if (rc == GB_OK)
		rc = isfinite(g->horizon)
		     ? gb_enc_set_real(o, b, "predictability_horizon", g->horizon, p)
		     : gb_enc_set_new(o, b, "predictability_horizon", json_null(), p);
	if (rc == GB_OK && isfinite(g->horizon))
		rc = gb_enc_set_new(o, b, "horizon_basis",
				    json_string(gb_sim_horizon_bases[g->horizon_kind]), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, b, "beyond_horizon", json_boolean(beyond), p);
	if (rc == GB_OK && beyond)
		rc = gb_enc_set_new(o, b, "note", json_string(
			"the run outlives its predictability horizon (chaos): beyond it no "
			"pointwise error holds, and only statistics of the motion (section "
			"distributions, spectra, Lyapunov exponents) are meaningful"), p);
	return rc;
}

/* accuracy.stiffness: Hairer's test (methods that have it). */
static gb_status gb_sim_enc_stiffness(json_t *acc, const gb_ode_stats *st, gb_problem *p)
{
	const char *b = "/accuracy/stiffness";
	json_t *o = json_object();
	gb_status rc = gb_enc_set_new(acc, "/accuracy", "stiffness", o, p);
	int stiff = st->stiff_run >= GB_STIFF_RUN;

	if (rc == GB_OK)
		rc = gb_enc_set_new(o, b, "detected", json_boolean(stiff), p);
	if (rc == GB_OK)
		rc = gb_sim_enc_count(o, b, "stiff_steps", st->stiff_steps, p);
	if (rc == GB_OK)
		rc = gb_sim_enc_count(o, b, "longest_run", st->stiff_run, p);
	if (rc == GB_OK && stiff)
		rc = gb_enc_set_new(o, b, "advice", json_string(
			"the step size was held back by stability for 15 or more steps in a row: "
			"the implicit method msbdf needs far fewer evaluations here"), p);
	return rc;
}

static const char *const gb_sim_unmet_reasons[] = {
	[GB_UNMET_NONE] = "unchecked", [GB_UNMET_HORIZON] = "horizon",
	[GB_UNMET_TOLERANCE] = "tolerance", [GB_UNMET_ATTEMPTS] = "attempts",
};

static gb_status gb_sim_enc_accuracy(json_t *doc, const gb_simulate_job *sj,
				     const gb_simulate_result *res, gb_problem *p)
{
	const gb_stepper_type *m = res->method ? res->method : sj->spec.method;
	const gb_ode_stats *st = &res->stats;
	const gb_global_error *g = &res->global;
	const char *b = "/accuracy";
	json_t *acc = json_object();
	gb_status rc = gb_enc_set_new(doc, "", "accuracy", acc, p);
	int targeted = sj->spec.target_error > 0;

	if (rc == GB_OK)
		rc = gb_enc_set_new(acc, b, "mode", json_string(targeted ? "error" : "method"), p);
	if (rc == GB_OK && targeted)
		rc = gb_enc_set_real(acc, b, "requested_error", sj->spec.target_error, p);
	if (rc == GB_OK && targeted)
		rc = gb_enc_set_new(acc, b, "target_met", json_boolean(res->target_met), p);
	if (rc == GB_OK && targeted && !res->target_met)
		rc = gb_enc_set_new(acc, b, "unmet_reason",
				    json_string(gb_sim_unmet_reasons[res->unmet]), p);
	if (rc == GB_OK && targeted)
		rc = gb_sim_enc_count(acc, b, "attempts", (unsigned long)res->attempts, p);
	if (rc == GB_OK && targeted)
		rc = gb_enc_set_new(acc, b, "picked", json_string(m == &gb_stepper_taylor ?
			"taylor, for a requested error of at most 1e-3: the fastest method of "
			"this build at equal error there on the work-precision benchmark (gimbal "
			"bench integrators: 1.4-2.6x dop853 on the periodic case, 1.4-3.5x on the "
			"chaotic one), with rtol = error / 100 and atol = rtol / 100, tightened until "
			"the measured global error, checked against an independent method, is at "
			"most the request (at most 4 runs)" :
			"dop853, for a requested error above 1e-3 (taylor for 1e-3 and below): at "
			"such errors dop853 and taylor are within the benchmark's scatter (gimbal "
			"bench integrators), with rtol = error / 100 and atol = rtol / 100, "
			"tightened until the measured global error, checked against an independent "
			"method, is at most the request (at most 4 runs)"), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(acc, b, "method", json_string(m->name), p);
	if (rc == GB_OK)
		rc = gb_sim_enc_count(acc, b, "order",
				      (unsigned long)gb_stepper_order(m, &res->ode), p);
	if (rc == GB_OK)
		rc = gb_sim_enc_method(acc, m, res, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(acc, b, "error_estimate", g->done ? g->value : st->err_sum, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(acc, b, "error_estimate_kind",
				    json_string(gb_sim_estimate_kind(g)), p);
	if (rc == GB_OK && g->done)
		rc = gb_sim_enc_global(acc, sj, res, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(acc, b, "local_error_sum", st->err_sum, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(acc, b, "local_error_max", st->err_max, p);
	if (rc == GB_OK)
		rc = gb_sim_enc_count(acc, b, "steps_accepted", st->accepted, p);
	if (rc == GB_OK)
		rc = gb_sim_enc_count(acc, b, "steps_rejected", st->rejected, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(acc, b, "h_min", st->h_min, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(acc, b, "h_max", st->h_max, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(acc, b, "section_landing", json_string("exact"), p);
	if (rc == GB_OK && m->stiffness != NULL)
		rc = gb_sim_enc_stiffness(acc, st, p);
	return rc;
}

/*
 * cost: the whole job (every attempt of an error-targeted run and the estimate's
 * companion runs), the steps of the run returned, and the companion's evaluations.
 */
static gb_status gb_sim_enc_cost(json_t *doc, const gb_simulate_result *res, gb_problem *p)
{
	json_t *cost = json_object();
	gb_status rc = gb_enc_set_new(doc, "", "cost", cost, p);

	if (rc == GB_OK)
		rc = gb_enc_set_real(cost, "/cost", "wall_s", res->wall_total, p);
	if (rc == GB_OK)
		rc = gb_sim_enc_count(cost, "/cost", "rhs_evals", res->nfe_total, p);
	if (rc == GB_OK)
		rc = gb_sim_enc_count(cost, "/cost", "steps",
				      res->stats.accepted + res->stats.rejected, p);
	if (rc == GB_OK)
		rc = gb_sim_enc_count(cost, "/cost", "estimate_rhs_evals", res->global.nfe, p);
	return rc;
}

/* The sampled trajectory and the section, as "t", "x", "poincare", "poincare_t". */
static gb_status gb_sim_enc_arrays(json_t *doc, const gb_simulate_result *res,
				   gb_problem *p)
{
	json_t *a = NULL;
	gb_status rc;

	rc = gb_enc_reals(res->t, res->n, "/t", &a, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "t", a, p);
	if (rc == GB_OK)
		rc = gb_enc_rows3(res->x, res->n, "/x", &a, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "x", a, p);
	if (rc == GB_OK)
		rc = gb_enc_rows3(res->section_x, res->n_section, "/poincare", &a, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "poincare", a, p);
	if (rc == GB_OK)
		rc = gb_enc_reals(res->section_t, res->n_section, "/poincare_t", &a, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "poincare_t", a, p);
	return rc;
}

static const char *const gb_sim_component_names[] = {"alpha_dot", "beta", "beta_dot"};

/* spectrum.method: how the numbers were made, with this run's constants. */
static json_t *gb_sim_spectrum_method(const gb_spectrum *s)
{
	char text[1400];

	snprintf(text, sizeof text,
		 "Welch: n_samples evenly spaced samples of the component at tau = transient + "
		 "i dt, taken by dense output during the integration, mean removed; %zu "
		 "segments of %zu samples (a 5-smooth length; hop %zu, overlap = 1 - hop / "
		 "segment_length), "
		 "periodic Hann window, GSL mixed-radix real FFT; one-sided PSD with the density "
		 "scaling dt / (segments sum w^2), times parseval_scale so that sum psd df = "
		 "variance exactly. f in cycles per tau unit, f_eta = f / (eta / 2 pi). "
		 "broadband_share: share of power outside +-%g bins of m eta / (2 pi), m = 0, 1, "
		 "...; order_shares: the same around m eta / (2 pi q), near 0 for motion of "
		 "period q T (resolved: the bands cover at most half the axis). "
		 "spectral_flatness: geometric / arithmetic mean of the PSD over flatness_band "
		 "(f > 0). upper_half_share: power above nyquist / 2, a hint of aliasing. %s",
		 s->segments, s->seg_len, s->hop, s->harmonic_bins,
		 s->group > 1 ? "psd is averaged over groups of bins_averaged adjacent bins "
				"(the last group may be shorter), f is each group's mean frequency."
			      : "psd is at full resolution.");
	return json_string(text);
}

/* spectrum.order_shares: [{"order": q, "share", "resolved"}, ...]. */
static gb_status gb_sim_enc_orders(json_t *sp, const gb_spectrum *s, gb_problem *p)
{
	json_t *a = json_array();
	gb_status rc = gb_enc_set_new(sp, "/spectrum", "order_shares", a, p);
	char base[48];
	int q;

	for (q = 1; rc == GB_OK && q <= GB_SPECTRUM_ORDERS; q++) {
		json_t *o = json_object();

		snprintf(base, sizeof base, "/spectrum/order_shares/%d", q - 1);
		if (o == NULL || json_array_append_new(a, o) != 0) {
			gb_problem_set(p, 500, "job-failed", NULL, "", "out of memory while "
				       "encoding the result");
			return GB_ENOMEM;
		}
		rc = gb_enc_set_new(o, base, "order", json_integer(q), p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(o, base, "share", s->order_share[q - 1], p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(o, base, "resolved",
					    json_boolean(s->order_resolved[q - 1]), p);
	}
	return rc;
}

/* The spectrum block's members before its arrays: component .. bins_averaged. */
static gb_status gb_sim_enc_spectrum_head(json_t *sp, const gb_simulate_job *sj,
					  const gb_spectrum *s, gb_problem *p)
{
	const char *b = "/spectrum";
	int c = sj->spec.spectrum.component;
	gb_status rc;

	rc = gb_enc_set_new(sp, b, "component", json_integer(c), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(sp, b, "component_name",
				    json_string(gb_sim_component_names[c]), p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(sp, b, "dt", s->dt, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(sp, b, "nyquist", s->f_nyquist, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(sp, b, "nyquist_eta", s->f_nyquist / s->f_force, p);
	if (rc == GB_OK)
		rc = gb_sim_enc_count(sp, b, "n_samples", s->n_samples, p);
	if (rc == GB_OK)
		rc = gb_sim_enc_count(sp, b, "segments", s->segments, p);
	if (rc == GB_OK)
		rc = gb_sim_enc_count(sp, b, "segment_length", s->seg_len, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(sp, b, "overlap", s->overlap, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(sp, b, "window", json_string("hann"), p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(sp, b, "df", s->df, p);
	if (rc == GB_OK)
		rc = gb_sim_enc_count(sp, b, "bins_averaged", s->group, p);
	return rc;
}

/* The spectrum block's members after its arrays: mean .. method. */
static gb_status gb_sim_enc_spectrum_tail(json_t *sp, const gb_spectrum *s, gb_problem *p)
{
	const char *b = "/spectrum";
	double band[2] = {s->flat_lo, s->flat_hi};
	json_t *hb = NULL;
	gb_status rc;

	rc = gb_enc_set_real(sp, b, "mean", s->mean, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(sp, b, "variance", s->variance, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(sp, b, "parseval_scale", s->scale, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(sp, b, "broadband_share", s->broadband_share, p);
	if (rc == GB_OK)
		rc = gb_sim_enc_orders(sp, s, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(sp, b, "spectral_flatness", s->flatness, p);
	if (rc == GB_OK)
		rc = gb_enc_set_reals(sp, b, "flatness_band", band, 2, p);
	if (rc == GB_OK) {
		hb = json_object();
		rc = gb_enc_set_new(sp, b, "harmonic_band", hb, p);
	}
	if (rc == GB_OK)
		rc = gb_enc_set_real(hb, "/spectrum/harmonic_band", "half_width_bins",
				     s->harmonic_bins, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(hb, "/spectrum/harmonic_band", "half_width",
				     s->harmonic_bins * s->df, p);
	if (rc == GB_OK)
		rc = gb_sim_enc_count(hb, "/spectrum/harmonic_band", "harmonics",
				      s->n_harmonics, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(sp, b, "upper_half_share", s->upper_share, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(sp, b, "method", gb_sim_spectrum_method(s), p);
	return rc;
}

/* The spectrum block (see the method text and core/spectrum.h), as a tree. */
static gb_status gb_sim_enc_spectrum(json_t *doc, const gb_simulate_job *sj,
				     const gb_spectrum *s, gb_problem *p)
{
	const char *b = "/spectrum";
	json_t *sp = json_object();
	gb_status rc = gb_enc_set_new(doc, "", "spectrum", sp, p);

	if (rc == GB_OK)
		rc = gb_sim_enc_spectrum_head(sp, sj, s, p);
	if (rc == GB_OK)
		rc = gb_enc_set_reals(sp, b, "f", s->f, s->n_bins, p);
	if (rc == GB_OK)
		rc = gb_enc_set_reals(sp, b, "f_eta", s->f_eta, s->n_bins, p);
	if (rc == GB_OK)
		rc = gb_enc_set_reals(sp, b, "psd", s->psd, s->n_bins, p);
	if (rc == GB_OK)
		rc = gb_sim_enc_spectrum_tail(sp, s, p);
	return rc;
}

/* The small members after the arrays: invariants, accuracy, cost. */
static gb_status gb_sim_enc_tail(json_t *doc, const gb_simulate_job *sj,
				 const gb_simulate_result *res, gb_problem *p)
{
	gb_status rc = gb_sim_enc_invariants(doc, res, p);

	if (rc == GB_OK)
		rc = gb_sim_enc_accuracy(doc, sj, res, p);
	if (rc == GB_OK)
		rc = gb_sim_enc_cost(doc, res, p);
	return rc;
}

gb_status gb_simulate_result_encode(const gb_simulate_job *sj, const gb_simulate_result *res,
				    json_t **doc, gb_problem *p)
{
	json_t *d = json_object();
	gb_status rc = GB_ENOMEM;

	if (d == NULL) {
		gb_problem_set(p, 500, "job-failed", NULL, "",
			       "out of memory while encoding the result");
		goto cleanup;
	}
	rc = gb_enc_set_new(d, "", "kind", json_string("simulate"), p);
	if (rc == GB_OK)
		rc = gb_sim_enc_arrays(d, res, p);
	if (rc == GB_OK && res->has_spectrum)
		rc = gb_sim_enc_spectrum(d, sj, &res->spectrum, p);
	if (rc == GB_OK)
		rc = gb_sim_enc_tail(d, sj, res, p);
cleanup:
	if (rc != GB_OK) {
		json_decref(d);
		d = NULL;
	}
	*doc = d;
	return rc;
}

/* An upper bound of the text's bytes: 24 per real ("-2.2250738585072014e-308") and its
 * comma, 2 brackets per row, and 64 KB for the small members. */
static size_t gb_sim_text_bound(const gb_simulate_result *res)
{
	size_t row = 3 * 25 + 2, bins = res->has_spectrum ? res->spectrum.n_bins : 0;

	return 65536 + res->n * (25 + row) + res->n_section * (25 + row) + 3 * 25 * bins;
}

/* The spectrum block written into w: the tree of its small members, split around f,
 * f_eta and psd, which are written directly. */
static gb_status gb_sim_text_spectrum(gb_enc_text *w, const gb_simulate_job *sj,
				      const gb_spectrum *s, gb_problem *p)
{
	json_t *head = json_object(), *tail = json_object();
	gb_status rc = GB_ENOMEM;

	if (head == NULL || tail == NULL) {
		gb_problem_set(p, 500, "job-failed", NULL, "",
			       "out of memory while encoding the result");
		goto cleanup;
	}
	rc = gb_sim_enc_spectrum_head(head, sj, s, p);
	if (rc == GB_OK)
		rc = gb_enc_text_json(w, head, GB_ENC_OPEN, p);
	if (rc == GB_OK)
		rc = gb_enc_text_add(w, ",\"f\":", p);
	if (rc == GB_OK)
		rc = gb_enc_text_reals(w, s->f, s->n_bins, "/spectrum/f", p);
	if (rc == GB_OK)
		rc = gb_enc_text_add(w, ",\"f_eta\":", p);
	if (rc == GB_OK)
		rc = gb_enc_text_reals(w, s->f_eta, s->n_bins, "/spectrum/f_eta", p);
	if (rc == GB_OK)
		rc = gb_enc_text_add(w, ",\"psd\":", p);
	if (rc == GB_OK)
		rc = gb_enc_text_reals(w, s->psd, s->n_bins, "/spectrum/psd", p);
	if (rc == GB_OK)
		rc = gb_sim_enc_spectrum_tail(tail, s, p);
	if (rc == GB_OK)
		rc = gb_enc_text_add(w, ",", p);
	if (rc == GB_OK)
		rc = gb_enc_text_json(w, tail, GB_ENC_REST, p);
cleanup:
	json_decref(head);
	json_decref(tail);
	return rc;
}

gb_status gb_simulate_result_text(const gb_simulate_job *sj, const gb_simulate_result *res,
				  char **text, size_t *len, gb_problem *p)
{
	json_t *tail = NULL;
	gb_enc_text w;
	gb_status rc;

	*text = NULL;
	*len = 0;
	gb_enc_text_init(&w);
	rc = gb_enc_text_reserve(&w, gb_sim_text_bound(res), p);
	if (rc == GB_OK)
		rc = gb_enc_text_add(&w, "{\"kind\":\"simulate\",\"t\":", p);
	if (rc == GB_OK)
		rc = gb_enc_text_reals(&w, res->t, res->n, "/t", p);
	if (rc == GB_OK)
		rc = gb_enc_text_add(&w, ",", p);
	if (rc == GB_OK)
		rc = gb_enc_text_key(&w, "x", p);
	if (rc == GB_OK)
		rc = gb_enc_text_rows3(&w, res->x, res->n, "/x", p);
	if (rc == GB_OK)
		rc = gb_enc_text_add(&w, ",", p);
	if (rc == GB_OK)
		rc = gb_enc_text_key(&w, "poincare", p);
	if (rc == GB_OK)
		rc = gb_enc_text_rows3(&w, res->section_x, res->n_section, "/poincare", p);
	if (rc == GB_OK)
		rc = gb_enc_text_add(&w, ",", p);
	if (rc == GB_OK)
		rc = gb_enc_text_key(&w, "poincare_t", p);
	if (rc == GB_OK)
		rc = gb_enc_text_reals(&w, res->section_t, res->n_section, "/poincare_t", p);
	if (rc == GB_OK && res->has_spectrum) {
		rc = gb_enc_text_add(&w, ",", p);
		if (rc == GB_OK)
			rc = gb_enc_text_key(&w, "spectrum", p);
		if (rc == GB_OK)
			rc = gb_sim_text_spectrum(&w, sj, &res->spectrum, p);
	}
	if (rc == GB_OK && (tail = json_object()) == NULL) {
		gb_problem_set(p, 500, "job-failed", NULL, "",
			       "out of memory while encoding the result");
		rc = GB_ENOMEM;
	}
	if (rc == GB_OK)
		rc = gb_sim_enc_tail(tail, sj, res, p);
	if (rc == GB_OK)
		rc = gb_enc_text_add(&w, ",", p);
	if (rc == GB_OK)
		rc = gb_enc_text_json(&w, tail, GB_ENC_REST, p);
	if (rc == GB_OK)
		rc = gb_enc_text_take(&w, text, len, p);
	json_decref(tail);
	gb_enc_text_clear(&w);
	return rc;
}

/* The single task: run the core; the result struct is the partial result. */
static gb_status gb_sim_task(const void *spec, size_t i, gb_progress_fn progress, void *ctx,
			     void **out, gb_problem *p)
{
	const gb_simulate_job *sj = spec;
	gb_simulate_result *res = calloc(1, sizeof *res);
	gb_report_to to = { progress, ctx };
	gb_simulate_spec s = sj->spec;
	gb_ckpt_sim ck;
	gb_error err;
	gb_status rc;

	(void)i;
	*out = NULL;
	if (res == NULL) {
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		return GB_ENOMEM;
	}
	memset(&err, 0, sizeof err);
	s.stage = gb_report_core_stage;   /* the stages and periods, for the event stream */
	s.stage_ctx = &to;
	gb_ckpt_sim_init(&ck, &s, progress, ctx);    /* the sink's checkpoints, if any */
	rc = gb_simulate_run(&s, progress, ctx, res, &err);
	gb_ckpt_sim_resumed(&ck, &err, rc);
	if (rc == GB_EINVAL && s.resume != NULL && strcmp(err.field, "resume") == 0) {
		/* a state that does not fit: from the start */
		memset(&err, 0, sizeof err);
		s.resume = NULL;
		rc = gb_simulate_run(&s, progress, ctx, res, &err);
	}
	gb_ckpt_sim_clear(&ck);
	if (rc != GB_OK) {
		free(res);
		return gb_core_failed(rc, &err, p);
	}
	*out = res;
	return GB_OK;
}

static void gb_sim_task_free(void *out)
{
	gb_simulate_result_clear(out);
	free(out);
}

static gb_status gb_sim_reduce(const void *spec, void *const *outs, size_t n, char **result,
			       size_t *len, gb_problem *p)
{
	(void)n;
	return gb_simulate_result_text(spec, outs[0], result, len, p);
}

static int gb_sim_parse(const json_t *root, void *spec, gb_problem *p)
{
	return gb_simulate_job_parse(root, spec, p);
}

const gb_kind gb_kind_simulate = {
	.name = "simulate",
	.spec_size = sizeof(gb_simulate_job),
	.parse = gb_sim_parse,
	.doc = "One trajectory from an initial state: its time history (sampled by dense "
	       "output), the Poincare section tau = n T, the drift of the invariants where "
	       "they apply, and optionally the power spectrum of one component.",
	.fields = gb_simulate_rows,
	.clear = NULL,
	.ntasks = NULL,
	.run_task = gb_sim_task,
	.free_task = gb_sim_task_free,
	.reduce = gb_sim_reduce,
};
