/*
 * simulate_result.c: run a simulate job and encode its result document, in this order
 * (Jansson 2.14 keeps insertion order, so the text is deterministic given the numbers):
 *
 *   {"kind":"simulate","t":[..],"x":[[x1,x2,x3],..],"poincare":[[..],..],
 *    "poincare_t":[..],"invariants":{"p":{..},"E":{..}},"accuracy":{..},"cost":{..}}
 *
 * Only cost.wall_s differs between two runs of the same job.
 */
#include "api/internal.h"

#include <stdio.h>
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

/* The method's own fields: tolerances (adaptive) or the step (fixed). */
static gb_status gb_sim_enc_method(json_t *acc, const gb_simulate_job *sj,
				   const gb_simulate_result *res, gb_problem *p)
{
	const gb_simulate_spec *s = &sj->spec;
	gb_status rc;

	if (s->method->adaptive) {
		rc = gb_enc_set_real(acc, "/accuracy", "rtol", s->ode.rtol, p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(acc, "/accuracy", "atol", s->ode.atol, p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(acc, "/accuracy", "tolerance", s->ode.rtol, p);
		return rc;
	}
	rc = gb_enc_set_real(acc, "/accuracy", "h", s->ode.h, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(acc, "/accuracy", "h_used", res->h_used, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(acc, "/accuracy", "tolerance", json_null(), p);
	return rc;
}

static gb_status gb_sim_enc_accuracy(json_t *doc, const gb_simulate_job *sj,
				     const gb_simulate_result *res, gb_problem *p)
{
	const gb_stepper_type *m = sj->spec.method;
	const gb_ode_stats *st = &res->stats;
	const char *b = "/accuracy";
	json_t *acc = json_object();
	gb_status rc = gb_enc_set_new(doc, "", "accuracy", acc, p);

	if (rc == GB_OK)
		rc = gb_enc_set_new(acc, b, "method", json_string(m->name), p);
	if (rc == GB_OK)
		rc = gb_sim_enc_count(acc, b, "order", (unsigned long)m->order, p);
	if (rc == GB_OK)
		rc = gb_sim_enc_method(acc, sj, res, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(acc, b, "error_estimate", st->err_sum, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(acc, b, "error_estimate_kind", json_string(
			"sum of local error estimates (max norm), not propagated"), p);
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
	return rc;
}

static gb_status gb_sim_enc_cost(json_t *doc, const gb_simulate_result *res, gb_problem *p)
{
	json_t *cost = json_object();
	gb_status rc = gb_enc_set_new(doc, "", "cost", cost, p);

	if (rc == GB_OK)
		rc = gb_enc_set_real(cost, "/cost", "wall_s", res->wall_s, p);
	if (rc == GB_OK)
		rc = gb_sim_enc_count(cost, "/cost", "rhs_evals", res->stats.nfe, p);
	if (rc == GB_OK)
		rc = gb_sim_enc_count(cost, "/cost", "steps",
				      res->stats.accepted + res->stats.rejected, p);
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
	if (rc == GB_OK)
		rc = gb_sim_enc_invariants(d, res, p);
	if (rc == GB_OK)
		rc = gb_sim_enc_accuracy(d, sj, res, p);
	if (rc == GB_OK)
		rc = gb_sim_enc_cost(d, res, p);
cleanup:
	if (rc != GB_OK) {
		json_decref(d);
		d = NULL;
	}
	*doc = d;
	return rc;
}

/* The core's failure as a problem: 409 cancelled, 422 for a rejected input, else 500. */
static gb_status gb_sim_run_failed(gb_status s, const gb_error *err, gb_problem *p)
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

gb_status gb_simulate_job_run(const gb_simulate_job *sj, gb_progress_fn progress, void *ctx,
			      char **result, size_t *len, gb_problem *p)
{
	gb_simulate_result res;
	gb_error err;
	json_t *doc = NULL;
	gb_status rc;

	memset(&res, 0, sizeof res);
	memset(&err, 0, sizeof err);
	rc = gb_simulate_run(&sj->spec, progress, ctx, &res, &err);
	if (rc != GB_OK) {
		gb_sim_run_failed(rc, &err, p);
		goto cleanup;
	}
	rc = gb_simulate_result_encode(sj, &res, &doc, p);
	if (rc == GB_OK)
		rc = gb_enc_dump(doc, result, len, p);
cleanup:
	json_decref(doc);
	gb_simulate_result_clear(&res);
	return rc;
}
