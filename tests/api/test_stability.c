/*
 * test_stability.c: the stability job's spec (validation with JSON pointers, canonical
 * form) and its result document (fields, verdicts at the paper's parameters, the chart
 * as tasks). References: API.md and api.h for statuses and pointers; the numbers are
 * checked in tests/core/test_stability.c, here only their place and consistency
 * (Liouville residual <= 1e-9, error estimate <= 1e-6 at rtol 1e-12).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "api/api.h"
#include "tests/test.h"

/* s with ' replaced by " (static buffer: one spec at a time). */
static const char *gb_q(const char *s)
{
	static char buf[4096];
	size_t i;

	for (i = 0; s[i] != '\0' && i + 1 < sizeof buf; i++)
		buf[i] = s[i] == '\'' ? '"' : s[i];
	buf[i] = '\0';
	return buf;
}

static gb_job *gb_parse_q(const char *spec, gb_problem *p)
{
	const char *text = gb_q(spec);

	return gb_job_parse(text, strlen(text), p);
}

typedef struct bad_spec {
	const char *spec;     /* single-quoted JSON */
	int status;           /* expected HTTP status */
	const char *type;     /* expected slug */
	const char *pointer;  /* expected JSON pointer */
} bad_spec;

#define ST "'kind':'stability',"
#define AX "{'from':0,'to':1,'count':3}"

static const bad_spec bad_specs[] = {
	{"{" ST "'initial':[1,2,3]}", 422, "unknown-field", "/initial"},
	{"{" ST "'model':{'J14':1}}", 422, "unknown-field", "/model/J14"},
	{"{" ST "'model':{'gamma':'big'}}", 422, "invalid-type", "/model/gamma"},
	{"{" ST "'model':[]}", 422, "invalid-type", "/model"},
	{"{" ST "'model':{'J13':0.5}}", 422, "invalid-physics", "/model"},
	{"{" ST "'model':{'eta':0}}", 422, "invalid-physics", "/model/eta"},
	{"{" ST "'model':{'eta':0.001}}", 422, "out-of-range", "/model"},
	{"{" ST "'integrator':{'h':0.1}}", 422, "unknown-field", "/integrator/h"},
	{"{" ST "'integrator':{'method':'rk4'}}", 422, "out-of-range", "/integrator/method"},
	{"{" ST "'integrator':{'method':7}}", 422, "invalid-type", "/integrator/method"},
	{"{" ST "'integrator':{'rtol':1e-3}}", 422, "out-of-range", "/integrator/rtol"},
	{"{" ST "'integrator':{'rtol':0}}", 422, "out-of-range", "/integrator/rtol"},
	{"{" ST "'integrator':3}", 422, "invalid-type", "/integrator"},
	{"{" ST "'chart':1}", 422, "invalid-type", "/chart"},
	{"{" ST "'chart':{'gamma':" AX "}}", 422, "missing-field", "/chart/eta"},
	{"{" ST "'chart':{'gamma':" AX ",'eta':" AX ",'k1':" AX "}}", 422, "unknown-field",
	 "/chart/k1"},
	{"{" ST "'chart':{'gamma':{'from':0,'to':1},'eta':" AX "}}", 422, "missing-field",
	 "/chart/gamma/count"},
	{"{" ST "'chart':{'gamma':{'from':0,'to':1,'count':2.5},'eta':{'from':1,'to':2,"
	 "'count':2}}}", 422, "invalid-type", "/chart/gamma/count"},
	{"{" ST "'chart':{'gamma':{'from':0,'to':1,'count':202},'eta':{'from':1,'to':2,"
	 "'count':2}}}", 422, "out-of-range", "/chart/gamma/count"},
	{"{" ST "'chart':{'gamma':{'from':1,'to':0,'count':2},'eta':{'from':1,'to':2,"
	 "'count':2}}}", 422, "out-of-range", "/chart/gamma/to"},
	{"{" ST "'chart':{'gamma':{'from':0,'to':1,'count':1},'eta':{'from':1,'to':2,"
	 "'count':2}}}", 422, "out-of-range", "/chart/gamma/count"},
	{"{" ST "'chart':{'gamma':{'from':0,'to':1,'count':2},'eta':{'from':0,'to':2,"
	 "'count':2}}}", 422, "invalid-physics", "/chart/eta/from"},
	{"{" ST "'chart':{'gamma':{'from':0,'to':1,'count':2},'eta':{'from':1,'to':'x',"
	 "'count':2}}}", 422, "invalid-type", "/chart/eta/to"},
	{"{" ST "'chart':{'gamma':{'from':0,'to':1e7,'count':2},'eta':{'from':1,'to':2,"
	 "'count':2}}}", 422, "invalid-physics", "/chart/gamma/to"},
	{"{" ST "'chart':{'gamma':{'from':0,'to':100,'count':2},'eta':{'from':0.01,'to':2,"
	 "'count':2}}}", 422, "out-of-range", "/chart/eta/from"},
	{"{" ST "'chart':{'gamma':{'from':2.5,'to':3.1,'count':201},'eta':{'from':0.05,"
	 "'to':0.1,'count':201}}}", 422, "out-of-range", "/chart"},
	{"{" ST "'model':{'gamma':1,'gamma':2}}", 400, "invalid-json", ""},
};

static void test_bad_specs(void)
{
	size_t i;

	for (i = 0; i < sizeof bad_specs / sizeof bad_specs[0]; i++) {
		const bad_spec *b = &bad_specs[i];
		gb_problem p;
		gb_job *job;

		memset(&p, 0, sizeof p);
		job = gb_parse_q(b->spec, &p);
		GB_CHECK(job == NULL, "bad spec %zu accepted: %s", i, gb_q(b->spec));
		gb_job_free(job);
		GB_CHECK(p.status == b->status, "spec %zu: status %d, want %d (%s)", i, p.status,
			 b->status, p.detail);
		GB_CHECK(strcmp(p.type, b->type) == 0, "spec %zu: type %s, want %s (%s)", i,
			 p.type, b->type, p.detail);
		GB_CHECK(strcmp(p.pointer, b->pointer) == 0, "spec %zu: pointer '%s', want '%s' "
			 "(%s)", i, p.pointer, b->pointer, p.detail);
		GB_CHECK(p.detail[0] != '\0', "spec %zu: empty detail", i);
	}
}

/* The canonical text of a spec (malloc'd), or NULL when it does not parse. */
static char *gb_canon_of(const char *spec)
{
	gb_problem p;
	gb_job *job = gb_parse_q(spec, &p);
	char *s;

	if (job == NULL) {
		fprintf(stderr, "spec refused: %s: %s %s\n", gb_q(spec), p.pointer, p.detail);
		return NULL;
	}
	s = strdup(gb_job_canonical(job));
	gb_job_free(job);
	return s;
}

static const char gb_default_canonical[] =
	"{\"integrator\":{\"method\":\"dop853\",\"rtol\":1e-12},\"kind\":\"stability\","
	"\"model\":{\"J11\":0.4,\"J12\":0.11,\"J13\":0.13,\"J22\":0.37,\"J23\":0.12,"
	"\"J33\":0.35,\"eta\":0.12,\"gamma\":2.7,\"k1\":0.15,\"k2\":0.15}}";

static void test_canonical(void)
{
	/* the same job in different spellings: defaults omitted or written, key order,
	 * integer vs real numbers */
	static const char *const same[] = {
		"{'kind':'stability'}",
		"{'model':{'gamma':2.7},'kind':'stability'}",
		"{'kind':'stability','integrator':{'rtol':1e-12,'method':'dop853'}}",
		"{'kind':'stability','model':{'eta':0.12,'J11':0.40,'k2':1.5e-1},"
		"'integrator':{}}",
	};
	static const char *const charts[] = {
		"{'kind':'stability','chart':{'gamma':{'count':3,'from':0,'to':1},"
		"'eta':{'from':5,'to':10,'count':2}}}",
		"{'chart':{'eta':{'count':2.0,'to':10.0,'from':5},'gamma':{'to':1,'from':0.0,"
		"'count':3}},'kind':'stability','model':{}}",
	};
	char *a, *b;
	size_t i;

	a = gb_canon_of(same[0]);
	GB_CHECK(a != NULL && strcmp(a, gb_default_canonical) == 0,
		 "default canonical text: %s", a ? a : "(null)");
	for (i = 1; a != NULL && i < sizeof same / sizeof same[0]; i++) {
		b = gb_canon_of(same[i]);
		GB_CHECK(b != NULL && strcmp(a, b) == 0, "canonical of %s: %s", same[i],
			 b ? b : "(null)");
		free(b);
	}
	/* the canonical text is itself a spec with the same canonical text */
	b = a ? gb_canon_of(a) : NULL;
	GB_CHECK(b != NULL && strcmp(a, b) == 0, "canonical text parses back to itself");
	free(b);
	free(a);
	a = gb_canon_of(charts[0]);
	b = gb_canon_of(charts[1]);
	GB_CHECK(a != NULL && b != NULL && strcmp(a, b) == 0, "chart canonical invariance");
	GB_CHECK(a != NULL && strstr(a, "{\"chart\":{\"eta\":{\"count\":2,\"from\":5,\"to\":10},"
				     "\"gamma\":{\"count\":3,\"from\":0,\"to\":1}},") == a,
		 "chart canonical text: %s", a ? a : "(null)");
	free(b);
	b = a ? gb_canon_of(a) : NULL;
	GB_CHECK(b != NULL && a != NULL && strcmp(a, b) == 0, "chart canonical parses back");
	free(a);
	free(b);
	a = gb_canon_of("{'kind':'stability','integrator':{'method':'dopri5'}}");
	GB_CHECK(a != NULL && strcmp(a, gb_default_canonical) != 0,
		 "another method is another job");
	free(a);
}

/* Run a spec; the parsed result document (caller decrefs) or NULL. */
static json_t *gb_run(const char *spec, size_t *ntasks)
{
	gb_problem p;
	gb_job *job = gb_parse_q(spec, &p);
	char *text = NULL;
	size_t len;
	json_t *doc = NULL;

	if (job == NULL) {
		fprintf(stderr, "refused: %s %s\n", p.pointer, p.detail);
		return NULL;
	}
	*ntasks = gb_job_ntasks(job);
	if (gb_job_run(job, NULL, NULL, &text, &len, &p) == GB_OK)
		doc = json_loadb(text, len, 0, NULL);
	else
		fprintf(stderr, "run failed: %d %s\n", p.status, p.detail);
	GB_CHECK(text == NULL || (len > 0 && text[len - 1] == '\n'), "one final newline");
	free(text);
	gb_job_free(job);
	return doc;
}

static int gb_is_pairs(const json_t *a, size_t n)
{
	size_t i;

	if (!json_is_array(a) || json_array_size(a) != n)
		return 0;
	for (i = 0; i < n; i++) {
		const json_t *z = json_array_get(a, i);

		if (!json_is_array(z) || json_array_size(z) != 2 ||
		    !json_is_number(json_array_get(z, 0)) || !json_is_number(json_array_get(z, 1)))
			return 0;
	}
	return 1;
}

static void test_result_fields(void)
{
	static const char *const eq_keys[] = {
		"name", "state", "jacobian", "eigenvalues", "verdict", "verdict_test",
		"lyapunov_function", "floquet_multipliers", "forced_verdict",
		"forced_verdict_test", "floquet", NULL
	};
	static const char *const lf_keys[] = {
		"V", "positive_definite", "sylvester_minors", "Vdot", "paper_Vdot_holds",
		"negative_semidefinite", "zero_set", "verdict", "argument", NULL
	};
	size_t nt = 0, e, k;
	json_t *doc = gb_run("{'kind':'stability'}", &nt), *eqs, *acc, *cost;

	GB_CHECK(doc != NULL, "the default stability job runs");
	if (doc == NULL)
		return;
	GB_CHECK(nt == 1, "no chart: one task, got %zu", nt);
	GB_CHECK(json_object_get(doc, "chart") == NULL, "no chart field without a chart");
	eqs = json_object_get(doc, "equilibria");
	GB_CHECK(json_is_array(eqs) && json_array_size(eqs) == 2, "two equilibria");
	for (e = 0; json_is_array(eqs) && e < json_array_size(eqs); e++) {
		json_t *q = json_array_get(eqs, e), *lf = json_object_get(q, "lyapunov_function");
		double beta = json_number_value(json_array_get(json_object_get(q, "state"), 1));

		for (k = 0; eq_keys[k] != NULL; k++)
			GB_CHECK(json_object_get(q, eq_keys[k]) != NULL, "equilibrium %zu has %s",
				 e, eq_keys[k]);
		for (k = 0; lf_keys[k] != NULL; k++)
			GB_CHECK(json_object_get(lf, lf_keys[k]) != NULL,
				 "lyapunov_function %zu has %s", e, lf_keys[k]);
		GB_CHECK_ABS(beta, e == 0 ? 0 : M_PI, 0, "state %zu beta", e);
		GB_CHECK(gb_is_pairs(json_object_get(q, "eigenvalues"), 3), "eigenvalue pairs");
		GB_CHECK(gb_is_pairs(json_object_get(q, "floquet_multipliers"), 3),
			 "multiplier pairs");
		/* MODEL.md: unforced, inverted unstable, hanging stable; at gamma = 2.7 the
		 * vibration destabilises the hanging one too (tests/core/test_stability.c) */
		GB_CHECK(strcmp(json_string_value(json_object_get(q, "verdict")),
				e == 0 ? "unstable" : "stable") == 0, "unforced verdict %zu", e);
		GB_CHECK(strcmp(json_string_value(json_object_get(q, "forced_verdict")),
				"unstable") == 0, "forced verdict %zu at gamma 2.7", e);
		GB_CHECK(json_is_true(json_object_get(lf, "paper_Vdot_holds")),
			 "the paper's Vdot holds at %zu", e);
		GB_CHECK(json_is_boolean(json_object_get(lf, "positive_definite")) &&
			 json_is_true(json_object_get(lf, "positive_definite")) == (e == 1),
			 "V positive definite only at the hanging position");
		GB_CHECK(strcmp(json_string_value(json_object_get(lf, "verdict")), e == 0
				? "unstable" : "asymptotically stable") == 0, "Lyapunov verdict %zu", e);
		GB_CHECK(json_number_value(json_object_get(json_object_get(q, "floquet"),
				"liouville_residual")) <= 1e-9, "Liouville residual <= 1e-9");
	}
	acc = json_object_get(doc, "accuracy");
	cost = json_object_get(doc, "cost");
	GB_CHECK(json_is_string(json_object_get(acc, "method")), "accuracy.method");
	GB_CHECK_ABS(json_number_value(json_object_get(acc, "tolerance")), 1e-12, 0,
		     "accuracy.tolerance");
	GB_CHECK(json_number_value(json_object_get(acc, "error_estimate")) <= 1e-6,
		 "multipliers agree with the companion to 1e-6 (rtol 1e-12 vs 1e-10)");
	GB_CHECK(json_is_number(json_object_get(cost, "wall_s")), "cost.wall_s");
	GB_CHECK(json_integer_value(json_object_get(cost, "rhs_evals")) > 0, "cost.rhs_evals");
	json_decref(doc);
}

static void test_chart(void)
{
	size_t nt = 0, i;
	json_t *doc = gb_run("{'kind':'stability','model':{'gamma':20,'eta':10},"
			     "'chart':{'gamma':{'from':0,'to':20,'count':3},"
			     "'eta':{'from':5,'to':10,'count':2}}}", &nt);
	json_t *c, *inv, *hang, *mod;

	GB_CHECK(doc != NULL, "a chart job runs");
	if (doc == NULL)
		return;
	GB_CHECK(nt == 4, "tasks: 1 + 3 rows, got %zu", nt);
	c = json_object_get(doc, "chart");
	inv = json_object_get(json_object_get(c, "verdict"), "inverted");
	hang = json_object_get(json_object_get(c, "verdict"), "hanging");
	mod = json_object_get(json_object_get(c, "modulus_max"), "inverted");
	GB_CHECK(json_array_size(json_object_get(c, "gamma")) == 3, "3 gamma values");
	GB_CHECK(json_array_size(json_object_get(c, "eta")) == 2, "2 eta values");
	GB_CHECK(json_array_size(inv) == 3 && json_array_size(hang) == 3 &&
		 json_array_size(mod) == 3, "3 rows each");
	for (i = 0; i < json_array_size(inv); i++)
		GB_CHECK(json_array_size(json_array_get(inv, i)) == 2 &&
			 json_array_size(json_array_get(mod, i)) == 2, "row %zu has 2 columns", i);
	/* gamma = 0: the inverted position unstable; gamma = 20, eta = 10: stabilised by
	 * the vibration (Kapitza), as the equilibria block at these parameters says */
	GB_CHECK(json_integer_value(json_array_get(json_array_get(inv, 0), 0)) == 1,
		 "chart: inverted unstable at gamma 0");
	GB_CHECK(json_integer_value(json_array_get(json_array_get(inv, 2), 1)) == -1,
		 "chart: inverted stable at gamma 20, eta 10");
	GB_CHECK(strcmp(json_string_value(json_object_get(json_array_get(json_object_get(doc,
			"equilibria"), 0), "forced_verdict")), "stable") == 0,
		 "equilibria block: inverted stable at gamma 20, eta 10");
	json_decref(doc);
}

/* Tasks run in any order give the same text as gb_job_run (but for cost.wall_s). */
static void test_tasks_any_order(void)
{
	const char *spec = gb_q("{'kind':'stability','chart':{'gamma':{'from':0,'to':1,"
				"'count':2},'eta':{'from':1,'to':2,'count':2}}}");
	gb_problem p;
	gb_job *job = gb_job_parse(spec, strlen(spec), &p);
	gb_task_result *r[3] = { NULL, NULL, NULL };
	char *a = NULL, *b = NULL, *wa, *wb;
	size_t la, lb, i;
	int ok = job != NULL && gb_job_ntasks(job) == 3;

	GB_CHECK(ok, "a 2-row chart is 3 tasks");
	for (i = 3; ok && i-- > 0;)
		ok = gb_job_run_task(job, i, NULL, NULL, &r[i], &p) == GB_OK;
	ok = ok && gb_job_reduce(job, r, &a, &la, &p) == GB_OK &&
	     gb_job_run(job, NULL, NULL, &b, &lb, &p) == GB_OK;
	GB_CHECK(ok, "tasks in reverse order and reduce");
	if (ok) {
		/* cut at "wall_s": everything before it is the same */
		wa = strstr(a, "\"wall_s\"");
		wb = strstr(b, "\"wall_s\"");
		GB_CHECK(wa != NULL && wb != NULL && wa - a == wb - b &&
			 memcmp(a, b, (size_t)(wa - a)) == 0, "same result text before wall_s");
	}
	for (i = 0; i < 3; i++)
		gb_task_result_free(r[i]);
	free(a);
	free(b);
	gb_job_free(job);
}

int main(void)
{
	test_bad_specs();
	test_canonical();
	test_result_fields();
	test_chart();
	test_tasks_any_order();
	return gb_test_done();
}
