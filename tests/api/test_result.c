/*
 * test_result.c: running a job and encoding its result document. References: the field
 * list and order of the simulate result (api layer brief, API.md), the invariants of
 * MODEL.md (momentum p conserved when k1 = 0, energy E when also k2 = gamma = 0), and
 * the rule that a non-finite value fails the job, naming its place.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "api/api.h"
#include "api/internal.h"
#include "tests/test.h"

/* Parse spec, run it; the result text (caller frees) or NULL with p filled. */
static char *gb_run_spec(const char *spec, gb_progress_fn progress, void *ctx,
			 gb_status *status, gb_problem *p)
{
	gb_job *job = gb_job_parse(spec, strlen(spec), p);
	char *text = NULL;
	size_t len = 0;
	gb_status rc = GB_EINVAL;

	if (job != NULL) {
		rc = gb_job_run(job, progress, ctx, &text, &len, p);
		if (rc == GB_OK)
			GB_CHECK(strlen(text) == len, "result length");
	} else {
		fprintf(stderr, "spec rejected: %s %s\n", p->pointer, p->detail);
	}
	if (status != NULL)
		*status = rc;
	gb_job_free(job);
	return text;
}

/* The keys of obj equal the NULL-terminated list, in that order. */
static int gb_keys_are(json_t *obj, const char *const keys[])
{
	const char *key;
	json_t *v;
	size_t i = 0;

	json_object_foreach(obj, key, v) {
		if (keys[i] == NULL || strcmp(key, keys[i]) != 0)
			return 0;
		i++;
	}
	return keys[i] == NULL;
}

static void test_simulate_dopri5(void)
{
	static const char *const top[] = {"kind", "t", "x", "poincare", "poincare_t",
					  "invariants", "accuracy", "cost", NULL};
	static const char *const acc[] = {"mode", "method", "order", "rtol", "atol",
					  "tolerance", "error_estimate", "error_estimate_kind",
					  "global", "local_error_sum", "local_error_max",
					  "steps_accepted", "steps_rejected", "h_min", "h_max",
					  "section_landing", "stiffness", NULL};
	static const char *const cost[] = {"wall_s", "rhs_evals", "steps", "estimate_rhs_evals",
					   NULL};
	const char *spec = "{\"kind\":\"simulate\",\"t_end\":10,\"output\":{\"max_points\":5},"
			   "\"integrator\":{\"method\":\"dopri5\",\"rtol\":1e-10,\"atol\":1e-12}}";
	gb_problem p;
	char *text = gb_run_spec(spec, NULL, NULL, NULL, &p), *again, *cut1, *cut2;
	json_t *doc, *t, *x, *a, *c;
	size_t n;

	GB_CHECK(text != NULL, "short simulate runs (%s)", text ? "" : p.detail);
	if (text == NULL)
		return;
	n = strlen(text);
	GB_CHECK(n > 2 && text[n - 1] == '\n' && text[n - 2] != '\n', "exactly one final \\n");
	doc = json_loads(text, JSON_REJECT_DUPLICATES, NULL);
	GB_CHECK(doc != NULL, "result is JSON");
	GB_CHECK(gb_keys_are(doc, top), "top-level fields in order");
	GB_CHECK(json_object_get(doc, "spectrum") == NULL, "no spectrum unless asked for");
	t = json_object_get(doc, "t");
	x = json_object_get(doc, "x");
	GB_CHECK(json_array_size(t) == 5 && json_array_size(x) == 5, "max_points samples");
	GB_CHECK(json_array_size(json_array_get(x, 4)) == 3, "a state has 3 components");
	GB_CHECK_ABS(json_number_value(json_array_get(t, 0)), 0.0, 0.0, "t[0] = 0 (exact)");
	GB_CHECK_ABS(json_number_value(json_array_get(t, 4)), 10.0, 0.0, "t[4] = t_end (exact)");
	GB_CHECK_ABS(json_number_value(json_array_get(json_array_get(x, 0), 1)), 3.0, 0.0,
		     "x[0] is the initial state (exact)");
	/* T = 52.36 > t_end: the only section time in [0, 10] is tau = 0. */
	GB_CHECK(json_array_size(json_object_get(doc, "poincare")) == 1 &&
		 json_array_size(json_object_get(doc, "poincare_t")) == 1, "one section point");
	GB_CHECK(json_object_size(json_object_get(doc, "invariants")) == 0,
		 "no invariant applies with k1 = 0.15");
	a = json_object_get(doc, "accuracy");
	GB_CHECK(gb_keys_are(a, acc), "accuracy fields in order (dopri5)");
	GB_CHECK(strcmp(json_string_value(json_object_get(a, "method")), "dopri5") == 0 &&
		 json_integer_value(json_object_get(a, "order")) == 5, "method and order");
	GB_CHECK_REL(json_number_value(json_object_get(a, "tolerance")), 1e-10, 0.0,
		     "tolerance = rtol (exact)");
	c = json_object_get(doc, "cost");
	GB_CHECK(gb_keys_are(c, cost), "cost fields in order");
	GB_CHECK(json_integer_value(json_object_get(c, "steps")) ==
		 json_integer_value(json_object_get(a, "steps_accepted")) +
		 json_integer_value(json_object_get(a, "steps_rejected")), "steps = acc + rej");
	GB_CHECK(json_integer_value(json_object_get(c, "rhs_evals")) > 0, "rhs_evals > 0");
	/* t_end = 10 < T: the estimate's companion runs to t_end and compares the end state. */
	GB_CHECK_ABS(json_number_value(json_object_get(json_object_get(a, "global"),
						       "t_prefix")), 10.0, 0.0, "estimate over [0, t_end]");
	GB_CHECK(json_integer_value(json_object_get(c, "estimate_rhs_evals")) > 0 &&
		 json_integer_value(json_object_get(c, "rhs_evals")) >
		 json_integer_value(json_object_get(c, "estimate_rhs_evals")),
		 "the companion's evaluations are counted in the total");
	json_decref(doc);

	/* Deterministic: everything before the cost block (which holds wall_s) repeats. */
	again = gb_run_spec(spec, NULL, NULL, NULL, &p);
	cut1 = strstr(text, "\"cost\":");
	cut2 = again ? strstr(again, "\"cost\":") : NULL;
	GB_CHECK(cut1 && cut2 && cut1 - text == cut2 - again &&
		 memcmp(text, again, (size_t)(cut1 - text)) == 0, "same result text twice");
	free(again);
	free(text);
}

static void test_simulate_rk4_invariants(void)
{
	static const char *const acc[] = {"mode", "method", "order", "h", "h_used",
					  "tolerance", "error_estimate", "error_estimate_kind",
					  "global", "local_error_sum", "local_error_max",
					  "steps_accepted", "steps_rejected", "h_min", "h_max",
					  "section_landing", NULL};
	const char *spec = "{\"kind\":\"simulate\",\"t_end\":10,\"output\":{\"max_points\":5},"
			   "\"model\":{\"k1\":0,\"k2\":0,\"gamma\":0},"
			   "\"integrator\":{\"method\":\"rk4\",\"h\":0.001}}";
	gb_problem p;
	char *text = gb_run_spec(spec, NULL, NULL, NULL, &p);
	json_t *doc = text ? json_loads(text, 0, NULL) : NULL;
	json_t *a = json_object_get(doc, "accuracy"), *inv = json_object_get(doc, "invariants");

	GB_CHECK(doc != NULL, "rk4 result is JSON (%s)", text ? "" : p.detail);
	GB_CHECK(gb_keys_are(a, acc), "accuracy fields in order (rk4)");
	GB_CHECK(json_is_null(json_object_get(a, "tolerance")), "rk4 tolerance is null");
	GB_CHECK(json_object_size(inv) == 2 && json_object_get(inv, "p") &&
		 json_object_get(inv, "E"), "both invariants apply to the free system");
	/* rk4 with h = 1e-3 over 10: global error ~ h^4 t, far below 1e-8. */
	GB_CHECK_ABS(json_number_value(json_object_get(json_object_get(inv, "E"),
						       "max_rel_drift")), 0.0, 1e-8,
		     "energy conserved (rk4, h = 1e-3, t = 10)");
	GB_CHECK_ABS(json_number_value(json_object_get(json_object_get(inv, "p"),
						       "max_rel_drift")), 0.0, 1e-8,
		     "momentum conserved (rk4, h = 1e-3, t = 10)");
	json_decref(doc);
	free(text);
}

/* Every method of this build runs through the api and reports its own accuracy block. */
/*
 * The default: an error-targeted run to 1e-6. The service picks taylor (the rule of
 * gb_simulate_pick: taylor up to 1e-3), says why, and the measured global error of the
 * paper's periodic case (20 T) is below the request: taylor at rtol 1e-7 has error
 * 3.7e-8 against a reference at 1e-14 (bench), the estimate measures ~5e-8, so the
 * target is met at the first attempt.
 */
static void test_simulate_default_error_mode(void)
{
	gb_problem p;
	char *text = gb_run_spec("{\"kind\":\"simulate\",\"output\":{\"max_points\":10}}",
				 NULL, NULL, NULL, &p);
	json_t *doc = text ? json_loads(text, 0, NULL) : NULL;
	json_t *a = json_object_get(doc, "accuracy"), *g = json_object_get(a, "global");
	double est = json_number_value(json_object_get(a, "error_estimate"));

	GB_CHECK(doc != NULL, "default simulate runs (%s)", text ? "" : p.detail);
	GB_CHECK(strcmp(json_string_value(json_object_get(a, "mode")), "error") == 0,
		 "default mode is error-targeted");
	GB_CHECK(strcmp(json_string_value(json_object_get(a, "method")), "taylor") == 0,
		 "taylor picked");
	GB_CHECK(json_integer_value(json_object_get(a, "order")) == 20 &&
		 json_number_value(json_object_get(a, "rtol")) == 1e-8,
		 "at rtol = error / 100 = 1e-8, order ceil(18.4) + 1 = 20");
	GB_CHECK(json_is_string(json_object_get(a, "picked")) &&
		 strncmp(json_string_value(json_object_get(a, "picked")), "taylor, for a "
			 "requested error of at most 1e-3", 45) == 0, "the pick is explained");
	GB_CHECK_ABS(json_number_value(json_object_get(a, "requested_error")), 1e-6, 0,
		     "requested error echoed");
	GB_CHECK(json_is_true(json_object_get(a, "target_met")) && est > 0 && est <= 1e-6,
		 "target met: estimate %.3g <= 1e-6", est);
	GB_CHECK(strcmp(json_string_value(json_object_get(g, "extent")), "full") == 0 &&
		 json_is_null(json_object_get(g, "predictability_horizon")) &&
		 json_is_false(json_object_get(g, "beyond_horizon")),
		 "full-horizon estimate, no horizon reached");
	json_decref(doc);
	free(text);
}

static void test_every_method(void)
{
	char spec[256], *text;
	const gb_stepper_type *type;
	json_t *doc, *a;
	gb_problem p;
	size_t i;

	for (i = 0; gb_stepper_names[i] != NULL; i++) {
		type = gb_stepper_find(gb_stepper_names[i]);
		snprintf(spec, sizeof spec, "{\"kind\":\"simulate\",\"t_end\":10,\"output\":"
			 "{\"max_points\":3},\"integrator\":{\"method\":\"%s\"}}",
			 gb_stepper_names[i]);
		text = gb_run_spec(spec, NULL, NULL, NULL, &p);
		doc = text ? json_loads(text, 0, NULL) : NULL;
		a = json_object_get(doc, "accuracy");
		GB_CHECK(doc != NULL, "method %s runs (%s)", gb_stepper_names[i],
			 text ? "" : p.detail);
		GB_CHECK(a && strcmp(json_string_value(json_object_get(a, "method")),
				     gb_stepper_names[i]) == 0 &&
			 json_integer_value(json_object_get(a, "order")) == type->order,
			 "method %s: name and order", gb_stepper_names[i]);
		GB_CHECK(a && (json_object_get(a, "rtol") != NULL) == (type->adaptive != 0) &&
			 (json_object_get(a, "h_used") != NULL) == (type->adaptive == 0),
			 "method %s: fields of its kind", gb_stepper_names[i]);
		json_decref(doc);
		free(text);
	}
}

/*
 * taylor's accuracy.order is the order it used: ceil(-ln rtol) + 1 within [6, 30], so
 * 15 at rtol 1e-6 (-ln 1e-6 = 13.8), 25 at 1e-10 (23.03), 30 at 1e-13 (29.9 + 1 = 31,
 * capped), 6 at 1e-2 (4.6 + 1, raised to the least order).
 */
static void test_taylor_order(void)
{
	static const struct { const char *rtol; long order; } c[] = {
		{ "1e-6", 15 }, { "1e-10", 25 }, { "1e-13", 30 }, { "1e-2", 6 },
	};
	char spec[256], *text;
	gb_problem p;
	size_t i;

	for (i = 0; i < sizeof c / sizeof c[0]; i++) {
		json_t *doc, *a;

		snprintf(spec, sizeof spec, "{\"kind\":\"simulate\",\"t_end\":10,\"output\":"
			 "{\"max_points\":3},\"integrator\":{\"method\":\"taylor\",\"rtol\":%s}}",
			 c[i].rtol);
		text = gb_run_spec(spec, NULL, NULL, NULL, &p);
		doc = text ? json_loads(text, 0, NULL) : NULL;
		a = json_object_get(doc, "accuracy");
		GB_CHECK(json_integer_value(json_object_get(a, "order")) == c[i].order,
			 "taylor at rtol %s reports order %ld (got %lld)", c[i].rtol, c[i].order,
			 (long long)json_integer_value(json_object_get(a, "order")));
		json_decref(doc);
		free(text);
	}
}

/*
 * output.spectrum: the block's fields in order, x still max_points long, the PSD at most
 * max_bins values whose integral is the variance (Parseval, 1e-12 relative: the core
 * scales it so; bins_averaged bins per value, the last value the rest), dt and Nyquist
 * from the sampling of [transient, t_end].
 */
static void test_simulate_spectrum(void)
{
	static const char *const top[] = {"kind", "t", "x", "poincare", "poincare_t",
					  "spectrum", "invariants", "accuracy", "cost", NULL};
	static const char *const keys[] = {"component", "component_name", "dt", "nyquist",
					   "nyquist_eta", "n_samples", "segments",
					   "segment_length", "overlap", "window", "df",
					   "bins_averaged", "f", "f_eta", "psd", "mean", "variance",
					   "parseval_scale", "broadband_share", "order_shares",
					   "spectral_flatness", "flatness_band", "harmonic_band",
					   "upper_half_share", "method", NULL};
	const char *spec = "{\"kind\":\"simulate\",\"t_end\":10000,\"transient\":2000,"
			   "\"output\":{\"max_points\":5,\"spectrum\":{\"max_bins\":100,"
			   "\"samples\":20000}},\"integrator\":{\"method\":\"dop853\","
			   "\"rtol\":1e-8,\"estimate\":\"none\"}}";
	gb_problem p;
	char *text = gb_run_spec(spec, NULL, NULL, NULL, &p);
	json_t *doc = text ? json_loads(text, 0, NULL) : NULL;
	json_t *sp = json_object_get(doc, "spectrum"), *psd = json_object_get(sp, "psd");
	double dt = json_number_value(json_object_get(sp, "dt"));
	double df = json_number_value(json_object_get(sp, "df")), sum = 0;
	size_t n = json_array_size(psd), g, i, L, full;

	GB_CHECK(doc != NULL, "spectrum run (%s)", text ? "" : p.detail);
	GB_CHECK(gb_keys_are(doc, top), "top-level fields with spectrum, in order");
	GB_CHECK(gb_keys_are(sp, keys), "spectrum fields in order");
	GB_CHECK(json_array_size(json_object_get(doc, "x")) == 5, "x stays at max_points");
	GB_CHECK(json_integer_value(json_object_get(sp, "component")) == 2 &&
		 strcmp(json_string_value(json_object_get(sp, "component_name")), "beta_dot") == 0,
		 "default component beta_dot");
	GB_CHECK(strcmp(json_string_value(json_object_get(sp, "window")), "hann") == 0, "hann");
	GB_CHECK(json_integer_value(json_object_get(sp, "n_samples")) == 20000, "20000 samples");
	GB_CHECK_REL(dt, 8000.0 / 19999, 1e-15, "dt = (t_end - transient) / (n - 1)");
	GB_CHECK_REL(json_number_value(json_object_get(sp, "nyquist")), 0.5 / dt, 1e-15,
		     "Nyquist = 1 / (2 dt)");
	GB_CHECK(n > 2 && n <= 100 && json_array_size(json_object_get(sp, "f")) == n &&
		 json_array_size(json_object_get(sp, "f_eta")) == n, "at most max_bins values");
	L = (size_t)json_integer_value(json_object_get(sp, "segment_length"));
	g = (size_t)json_integer_value(json_object_get(sp, "bins_averaged"));
	full = L / 2 + 1;
	GB_CHECK(g > 1 && (full + g - 1) / g == n, "bins averaged in groups of %zu", g);
	for (i = 0; i < n; i++)
		sum += json_number_value(json_array_get(psd, i)) * df *
		       (double)(i + 1 < n ? g : full - i * g);
	GB_CHECK_REL(sum, json_number_value(json_object_get(sp, "variance")), 1e-12,
		     "sum psd df = variance");
	GB_CHECK_REL(json_number_value(json_array_get(json_object_get(sp, "f_eta"), 1)),
		     json_number_value(json_array_get(json_object_get(sp, "f"), 1)) * 2 * M_PI /
		     0.12, 1e-12, "f_eta = f / (eta / 2 pi)");
	GB_CHECK(json_array_size(json_object_get(sp, "order_shares")) == 4, "orders 1 .. 4");
	GB_CHECK(json_is_number(json_object_get(sp, "broadband_share")) &&
		 json_is_number(json_object_get(sp, "spectral_flatness")) &&
		 json_is_string(json_object_get(sp, "method")), "measures and method");
	json_decref(doc);
	free(text);
}

static int gb_cancel_now(double fraction, void *ctx)
{
	(*(int *)ctx)++;
	return 1;
}

static void test_cancel(void)
{
	/* Long enough that the core reports progress (every 5 ms) before it ends. */
	const char *spec = "{\"kind\":\"simulate\",\"t_end\":1e6,\"output\":{\"max_points\":2}}";
	gb_problem p;
	gb_status rc;
	int calls = 0;
	char *text = gb_run_spec(spec, gb_cancel_now, &calls, &rc, &p);

	GB_CHECK(text == NULL && rc == GB_ECANCELED, "cancelled run returns GB_ECANCELED");
	GB_CHECK(calls == 1, "the callback was asked once (%d)", calls);
	GB_CHECK(p.status == 409 && strcmp(p.type, "cancelled") == 0, "409 cancelled");
	free(text);
}

/* The core's rejection of an input maps to 422 job-failed with the field's pointer. */
static void test_core_rejects(void)
{
	gb_simulate_job sj;
	gb_problem p;
	char *text = NULL;
	size_t len = 0;
	gb_status rc;

	memset(&sj, 0, sizeof sj);
	gb_model_init_paper(&sj.spec.model);
	sj.spec.t_end = -1.0;  /* what the parser never lets through */
	sj.spec.method = &gb_stepper_dopri5;
	sj.spec.max_points = 5;
	{
		void *out = NULL;

		rc = gb_kind_simulate.run_task(&sj, 0, NULL, NULL, &out, &p);
		GB_CHECK(rc == GB_EINVAL && out == NULL, "core rejects t_end < 0");
		(void)text;
		(void)len;
	}
	GB_CHECK(p.status == 422 && strcmp(p.type, "job-failed") == 0 &&
		 strcmp(p.pointer, "/t_end") == 0, "422 job-failed at /t_end (%d %s %s)",
		 p.status, p.type, p.pointer);
}

/* A non-finite value fails the encoding and names its place; nothing is dropped. */
static void test_nonfinite(void)
{
	double v[3] = {1.0, NAN, 2.0}, t[200], x[600];
	gb_simulate_result res;
	gb_simulate_job sj;
	gb_problem p;
	json_t *arr = NULL, *doc = NULL;
	gb_status rc;
	size_t i;

	rc = gb_enc_reals(v, 3, "/t", &arr, &p);
	GB_CHECK(rc == GB_ENONFINITE && arr == NULL, "NaN refused");
	GB_CHECK(p.status == 500 && strcmp(p.type, "job-failed") == 0 &&
		 strcmp(p.detail, "non-finite value at /t/1") == 0, "detail: %s", p.detail);
	rc = gb_enc_reals(v, 1, "/t", &arr, &p);
	GB_CHECK(rc == GB_OK && json_array_size(arr) == 1, "finite prefix encodes");
	json_decref(arr);

	memset(&sj, 0, sizeof sj);
	sj.spec.method = &gb_stepper_dopri5;
	memset(&res, 0, sizeof res);
	for (i = 0; i < 200; i++)
		t[i] = (double)i;
	for (i = 0; i < 600; i++)
		x[i] = 0.5 * (double)i;
	res.n = 200;
	res.t = t;
	res.x = x;
	res.section_t = t;
	res.section_x = x;
	res.n_section = 1;
	rc = gb_simulate_result_encode(&sj, &res, &doc, &p);
	GB_CHECK(rc == GB_OK && doc != NULL, "finite result encodes");
	json_decref(doc);

	x[3 * 123 + 1] = INFINITY;
	rc = gb_simulate_result_encode(&sj, &res, &doc, &p);
	GB_CHECK(rc == GB_ENONFINITE && doc == NULL, "inf in x fails the encoding");
	GB_CHECK(strcmp(p.detail, "non-finite value at /x/123/1") == 0, "detail: %s", p.detail);
	x[3 * 123 + 1] = 0.0;

	res.stats.h_min = NAN;
	rc = gb_simulate_result_encode(&sj, &res, &doc, &p);
	GB_CHECK(rc == GB_ENONFINITE && strcmp(p.detail, "non-finite value at /accuracy/h_min")
		 == 0, "detail: %s", p.detail);
	res.stats.h_min = 0.0;
	res.E.applies = 1;
	res.E.max_rel = -INFINITY;
	rc = gb_simulate_result_encode(&sj, &res, &doc, &p);
	GB_CHECK(rc == GB_ENONFINITE &&
		 strcmp(p.detail, "non-finite value at /invariants/E/max_rel_drift") == 0,
		 "detail: %s", p.detail);
	res.E.applies = 0;
	/* A non-finite PSD value names its place in the spectrum block. */
	{
		double f[3] = {0, 1, 2}, psd[3] = {1, NAN, 1};

		res.has_spectrum = 1;
		res.spectrum.n_bins = 3;
		res.spectrum.f = f;
		res.spectrum.f_eta = f;
		res.spectrum.psd = psd;
		res.spectrum.f_force = 1;
		res.spectrum.group = 1;
		rc = gb_simulate_result_encode(&sj, &res, &doc, &p);
		GB_CHECK(rc == GB_ENONFINITE &&
			 strcmp(p.detail, "non-finite value at /spectrum/psd/1") == 0,
			 "detail: %s", p.detail);
	}
}

int main(void)
{
	test_simulate_default_error_mode();
	test_simulate_dopri5();
	test_simulate_rk4_invariants();
	test_simulate_spectrum();
	test_every_method();
	test_taylor_order();
	test_cancel();
	test_core_rejects();
	test_nonfinite();
	return gb_test_done();
}
