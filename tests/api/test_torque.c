/*
 * test_torque.c: model.torque in job specs (api/spec_common.c): the parse, the canonical
 * text, the problems, the kinds that refuse it, and what a torque does to a job.
 *
 *   - canonical text: absent torque writes nothing (the id of a spec without a torque is
 *     the id it had before torques); defaults written (omega = eta, phase 0, t_on 0), so a
 *     spec giving them is the same job; keys sorted ("torque" after the model's numbers);
 *   - problems with the pointer of the field (/model/torque/amplitude, ...), and 422
 *     (every kind takes a torque now, control the last);
 *   - simulate: a constant torque m = value with value 0 is the run without a torque, byte
 *     for byte (m enters as - J11 m: adding 0 changes no rounding); a torque changes it;
 *     with k1 = 0 the momentum p (MODEL.md: dp/dtau = -k1 x1) is conserved under each
 *     torque kind: invariants.p's drift <= 1e-8 relative over 40 T at rtol 1e-11
 *     (measured 6e-10 .. 1.7e-9: the integration error, deterministic);
 *   - a torque scan where chaos exists: a lyapunov sweep over torque.value at gamma 2.822
 *     from the chaotic state of set O (contract13.md: +0.0243 per tau): lambda1 > 3 of
 *     its errors above 0 at torque 0, and below 0 by more than 3 errors + 1e-3 at 0.02
 *     and 0.05 (measured: +0.024 +- 0.002 at 0; -0.057 and -0.145 beyond, periodic
 *     orbits whose error is ~1e-14), on the batched path; the same sweep's tasks run in
 *     reverse order and reduced give the same text up to cost (results do not depend on
 *     which worker ran which task), and its value 0.05 through the scalar path (hmax
 *     given) agrees within 1e-6;
 *   - a bifurcation sweep over torque.amplitude of a periodic torque (Omega = eta) and
 *     one over torque.value: period 0 (chaos) at 0, a periodic orbit at 0.05.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "api/api.h"
#include "tests/test.h"

static const char *gb_q(const char *s)
{
	static char buf[4096];
	size_t i;

	for (i = 0; s[i] != '\0' && i + 1 < sizeof buf; i++)
		buf[i] = s[i] == '\'' ? '"' : s[i];
	buf[i] = '\0';
	return buf;
}

static gb_job *parse_q(const char *spec, gb_problem *p)
{
	const char *text = gb_q(spec);

	memset(p, 0, sizeof *p);
	return gb_job_parse(text, strlen(text), p);
}

/* The canonical text of a spec (malloc'd), or NULL when it is refused. */
static char *canon(const char *spec)
{
	gb_problem p;
	gb_job *j = parse_q(spec, &p);
	char *c = j ? strdup(gb_job_canonical(j)) : NULL;

	if (j == NULL)
		fprintf(stderr, "refused: %s: %s\n", spec, p.detail);
	gb_job_free(j);
	return c;
}

static void check_canonical(void)
{
	char *a = canon("{'kind':'simulate'}"), *b = canon("{'kind':'simulate','model':{}}");
	char *c, *d, *e;

	GB_CHECK(a && b && strcmp(a, b) == 0 && strstr(a, "torque") == NULL,
		 "no torque: nothing written (%s)", a ? a : "");
	free(a);
	free(b);
	c = canon("{'kind':'simulate','model':{'torque':{'type':'periodic','amplitude':0.1}}}");
	d = canon("{'kind':'simulate','model':{'torque':{'t_on':0,'phase':0,'omega':0.12,"
		  "'amplitude':0.1,'type':'periodic'},'eta':0.12}}");
	GB_CHECK(c && d && strcmp(c, d) == 0, "defaults written: the same job");
	GB_CHECK(c && strstr(c, "\"k2\":0.15,\"torque\":{\"amplitude\":0.1,\"omega\":0.12,"
			     "\"phase\":0,\"t_on\":0,\"type\":\"periodic\"}}") != NULL,
		 "torque last in the model, its keys sorted, defaults (omega = eta): %s",
		 c ? c : "");
	free(c);
	free(d);
	c = canon("{'kind':'simulate','model':{'torque':{'type':'constant','value':-0.02,"
		  "'t_on':5}}}");
	GB_CHECK(c && strstr(c, "\"torque\":{\"t_on\":5,\"type\":\"constant\",\"value\":"
			     "-0.02}") != NULL, "constant: %s", c ? c : "");
	free(c);
	c = canon("{'kind':'simulate','model':{'torque':{'type':'square','amplitude':0.2,"
		  "'frequency':2000}}}");
	GB_CHECK(c && strstr(c, "\"torque\":{\"amplitude\":0.2,\"frequency\":2000,"
			     "\"t_on\":0,\"type\":\"square\"}") != NULL, "square: %s", c ? c : "");
	free(c);
	c = canon("{'kind':'simulate','model':{'torque':{'type':'constant','value':0.01}}}");
	e = canon("{'kind':'simulate','model':{'torque':{'type':'constant','value':0.02}}}");
	GB_CHECK(c && e && strcmp(c, e) != 0, "the torque is part of the job");
	free(c);
	free(e);
}

typedef struct bad {
	const char *spec;
	const char *type;
	const char *pointer;
	const char *says;     /* a piece of the detail (or NULL) */
} bad;

#define M(t) "{'kind':'simulate','model':{'torque':" t "}}"

static const bad bads[] = {
	{ M("1"), "invalid-type", "/model/torque", NULL },
	{ M("{}"), "missing-field", "/model/torque/type", NULL },
	{ M("{'type':3}"), "invalid-type", "/model/torque/type", NULL },
	{ M("{'type':'ramp'}"), "out-of-range", "/model/torque/type", "ramp" },
	{ M("{'type':'constant'}"), "missing-field", "/model/torque/value", NULL },
	{ M("{'type':'constant','value':'a'}"), "invalid-type", "/model/torque/value", NULL },
	{ M("{'type':'constant','value':2e6}"), "out-of-range", "/model/torque/value", NULL },
	{ M("{'type':'constant','amplitude':1}"), "unknown-field", "/model/torque/amplitude",
	  NULL },
	{ M("{'type':'constant','value':1,'t_on':-1}"), "out-of-range", "/model/torque/t_on",
	  NULL },
	{ M("{'type':'periodic'}"), "missing-field", "/model/torque/amplitude", NULL },
	{ M("{'type':'periodic','amplitude':1,'omega':-1}"), "out-of-range",
	  "/model/torque/omega", NULL },
	{ M("{'type':'periodic','amplitude':1,'phase':'x'}"), "invalid-type",
	  "/model/torque/phase", NULL },
	{ M("{'type':'periodic','amplitude':1,'frequency':1}"), "unknown-field",
	  "/model/torque/frequency", NULL },
	{ M("{'type':'square','amplitude':1}"), "missing-field", "/model/torque/frequency",
	  NULL },
	{ M("{'type':'square','amplitude':1,'frequency':0}"), "out-of-range",
	  "/model/torque/frequency", NULL },
	{ M("{'type':'square','amplitude':1,'frequency':1e5}"), "out-of-range",
	  "/model/torque/frequency", NULL },
	{ M("{'type':'square','amplitude':1,'frequency':1,'omega':1}"), "unknown-field",
	  "/model/torque/omega", NULL },
	/* the model's own fields are still checked, and before the torque */
	{ "{'kind':'simulate','model':{'torque':{'type':'ramp'},'k9':1}}", "unknown-field",
	  "/model/k9", NULL },
	{ "{'kind':'simulate','model':{'torque':{'type':'ramp'},'J11':-1}}", "invalid-physics",
	  "/model/J11", NULL },
	/* stability, ihb and basin take a torque: tests/api/test_torque_kinds.c */
};

static void check_problems(void)
{
	size_t i;

	for (i = 0; i < sizeof bads / sizeof bads[0]; i++) {
		gb_problem p;
		gb_job *j = parse_q(bads[i].spec, &p);
		GB_CHECK(j == NULL && p.status == 422 && strcmp(p.type, bads[i].type) == 0 &&
			 strcmp(p.pointer, bads[i].pointer) == 0 &&
			 (bads[i].says == NULL || strstr(p.detail, bads[i].says) != NULL),
			 "%s: want 422 %s at %s, got %d %s at %s (%s)", bads[i].spec,
			 bads[i].type, bads[i].pointer, p.status, p.type, p.pointer, p.detail);
		gb_job_free(j);
	}
}

static char *run(const char *spec)
{
	gb_problem p;
	gb_job *j = parse_q(spec, &p);
	char *res = NULL;
	size_t len;

	if (j == NULL || gb_job_run(j, NULL, NULL, &res, &len, &p) != GB_OK) {
		fprintf(stderr, "%s: %s\n", spec, p.detail);
		res = NULL;
	}
	gb_job_free(j);
	return res;
}

/* The result without its wall times and cost (which vary run to run): up to "accuracy". */
static int same_numbers(const char *a, const char *b)
{
	const char *ea = strstr(a, "\"accuracy\""), *eb = strstr(b, "\"accuracy\"");

	return ea && eb && ea - a == eb - b && memcmp(a, b, (size_t)(ea - a)) == 0;
}

static void check_simulate(void)
{
#define SIM_BASE(t) "{'kind':'simulate','model':{'gamma':2.822" t "},'initial':" \
	"[0.12065719425,0.371906306461,0.284287959965],'t_end':200," \
	"'integrator':{'method':'dop853','rtol':1e-9,'atol':1e-9},'output':{'max_points':50}}"
	char s0[1024], s1[1024], s2[1024];
	char *r0, *r1, *r2;

	snprintf(s0, sizeof s0, "%s", SIM_BASE(""));
	snprintf(s1, sizeof s1, "%s", SIM_BASE(",'torque':{'type':'constant','value':0}"));
	snprintf(s2, sizeof s2, "%s", SIM_BASE(",'torque':{'type':'constant','value':0.01}"));
	r0 = run(s0);
	r1 = run(s1);
	r2 = run(s2);
	GB_CHECK(r0 && r1 && same_numbers(r0, r1), "a zero torque is no torque, byte for byte");
	GB_CHECK(r0 && r2 && !same_numbers(r0, r2), "a torque of 0.01 changes the run");
	free(r0);
	free(r1);
	free(r2);
}

static json_t *run_json(const char *spec)
{
	char *t = run(spec);
	json_t *d = t ? json_loads(t, 0, NULL) : NULL;

	free(t);
	return d;
}

static double at(const json_t *d, const char *key, size_t i, size_t k)
{
	const json_t *row = json_array_get(json_object_get(d, key), i);

	return json_is_array(row) ? json_number_value(json_array_get(row, k))
				  : json_number_value(row);
}

static void check_invariant(void)
{
	static const char *const tq[] = {
		"{'type':'constant','value':0.05,'t_on':7}",
		"{'type':'periodic','amplitude':0.05,'omega':0.3,'phase':1}",
		"{'type':'square','amplitude':0.05,'frequency':2}",
	};
	size_t i;

	for (i = 0; i < 3; i++) {
		char spec[1024];
		json_t *d, *pinv;

		snprintf(spec, sizeof spec, "{'kind':'simulate','model':{'gamma':2.822,'k1':0,"
			 "'torque':%s},'initial':[0.12065719425,0.371906306461,0.284287959965],"
			 "'t_end':2094.3951023931954,'integrator':{'method':'dop853','rtol':1e-11,"
			 "'atol':1e-11},'output':{'max_points':10}}", tq[i]);
		d = run_json(spec);
		pinv = json_object_get(json_object_get(d, "invariants"), "p");
		GB_CHECK(json_is_number(json_object_get(pinv, "max_rel_drift")) &&
			 json_number_value(json_object_get(pinv, "max_rel_drift")) <= 1e-8,
			 "k1 = 0, torque %s: momentum drift %.3g <= 1e-8", tq[i],
			 json_number_value(json_object_get(pinv, "max_rel_drift")));
		printf("k1 = 0, torque %s: momentum drift (relative) %.3g\n", tq[i],
		       json_number_value(json_object_get(pinv, "max_rel_drift")));
		json_decref(d);
	}
}

/* The result text of job's tasks run in reverse order, then reduced. */
static char *run_reversed(const gb_job *job)
{
	size_t n = gb_job_ntasks(job), i, len;
	gb_task_result **res = calloc(n, sizeof *res);
	gb_problem p;
	char *text = NULL;
	int ok = res != NULL;

	for (i = n; ok && i-- > 0;)
		ok = gb_job_run_task(job, i, NULL, NULL, &res[i], &p) == GB_OK;
	if (ok && gb_job_reduce(job, res, &text, &len, &p) != GB_OK)
		text = NULL;
	for (i = 0; res != NULL && i < n; i++)
		gb_task_result_free(res[i]);
	free(res);
	return text;
}

static size_t before_cost(const char *t)
{
	const char *c = strstr(t, "\"cost\":");

	return c ? (size_t)(c - t) : strlen(t);
}

#define CHAOS_INITIAL "'initial':[0.12065719425,0.371906306461,0.284287959965]"
#define CHAOS_SCAN "{'kind':'lyapunov','model':{'gamma':2.822,'torque':{'type':'constant'," \
	"'value':0}}," CHAOS_INITIAL ",'transient_periods':200,'periods':400," \
	"'sweep':{'parameter':'torque.value','mode':'fixed','values':[0,0.02,0.05]}"

static void check_chaos_scan(void)
{
	gb_problem p;
	gb_job *j = parse_q(CHAOS_SCAN "}", &p);
	char *t1 = NULL, *t2 = NULL;
	json_t *d = NULL, *ds = NULL;
	size_t len, i;

	GB_CHECK(j != NULL, "the torque scan parses (%s)", p.detail);
	if (j == NULL)
		return;
	GB_CHECK(gb_job_run(j, NULL, NULL, &t1, &len, &p) == GB_OK, "torque scan (%s)",
		 p.detail);
	t2 = run_reversed(j);
	GB_CHECK(t1 && t2 && before_cost(t1) == before_cost(t2) &&
		 memcmp(t1, t2, before_cost(t1)) == 0, "tasks in reverse order: the same result");
	d = t1 ? json_loads(t1, 0, NULL) : NULL;
	GB_CHECK(d && strcmp(json_string_value(json_object_get(d, "parameter")),
			     "torque.value") == 0, "result parameter torque.value");
	for (i = 0; d && i < 3; i++) {
		double v = at(d, "values", i, 0), l1 = at(d, "exponents", i, 0);
		double e1 = at(d, "error", i, 0);

		printf("torque %.2f: lambda1 %+.4f +- %.4f\n", v, l1, e1);
		if (i == 0)
			GB_CHECK(l1 > 3 * e1 && l1 > 0, "chaos at torque 0: lambda1 %.4g +- %.2g",
				 l1, e1);
		else
			GB_CHECK(l1 < -(3 * e1 + 1e-3), "torque %.2f: lambda1 %.4g +- %.2g < 0", v,
				 l1, e1);
	}
	/* value 0.05 on the scalar path (hmax above T never binds: gb_lyapunov_run's run) */
	ds = run_json("{'kind':'lyapunov','model':{'gamma':2.822,'torque':{'type':'constant',"
		      "'value':0.05}}," CHAOS_INITIAL ",'transient_periods':200,'periods':400,"
		      "'integrator':{'method':'dop853','rtol':1e-8,'atol':1e-10,'hmax':1000}}");
	GB_CHECK(d && ds && fabs(at(ds, "exponents", 0, 0) - at(d, "exponents", 2, 0)) <= 1e-6,
		 "torque 0.05: batched %.9g, scalar %.9g", at(d, "exponents", 2, 0),
		 at(ds, "exponents", 0, 0));
	json_decref(d);
	json_decref(ds);
	free(t1);
	free(t2);
	gb_job_free(j);
}

static void check_bifurcation(void)
{
	static const char *const specs[] = {
		"{'kind':'bifurcation','model':{'gamma':2.822,'torque':{'type':'periodic',"
		"'amplitude':0}}," CHAOS_INITIAL ",'parameter':'torque.amplitude','values':[0,0.05],"
		"'mode':'fixed','transient_periods':300,'sample_periods':64}",
		"{'kind':'bifurcation','model':{'gamma':2.822,'torque':{'type':'constant',"
		"'value':0}}," CHAOS_INITIAL ",'parameter':'torque.value','values':[0,0.05],"
		"'mode':'follow','transient_periods':300,'sample_periods':64}",
	};
	size_t i;

	for (i = 0; i < 2; i++) {
		json_t *d = run_json(specs[i]);
		double p0 = at(d, "period", 0, 0), p1 = at(d, "period", 1, 0);

		GB_CHECK(d && p0 == 0 && p1 >= 1, "bifurcation %s: period 0 at 0 (%g), periodic "
			 "at 0.05 (%g)", i ? "torque.value (follow)" : "torque.amplitude (fixed)",
			 p0, p1);
		printf("bifurcation %s: periods %g at 0, %g at 0.05\n", i ? "torque.value" :
		       "torque.amplitude", p0, p1);
		json_decref(d);
	}
}

int main(void)
{
	check_canonical();
	check_problems();
	check_simulate();
	check_invariant();
	check_chaos_scan();
	check_bifurcation();
	return gb_test_done();
}
