/*
 * test_torque.c: model.torque in job specs (api/spec_common.c): the parse, the canonical
 * text, the problems, the kinds that refuse it, and what a torque does to a job.
 *
 *   - canonical text: absent torque writes nothing (the id of a spec without a torque is
 *     the id it had before torques); defaults written (omega = eta, phase 0, t_on 0), so a
 *     spec giving them is the same job; keys sorted ("torque" after the model's numbers);
 *   - problems with the pointer of the field (/model/torque/amplitude, ...), and 422
 *     invalid-combination at /model/torque naming the kind for kinds that take none;
 *   - simulate: a constant torque m = value with value 0 is the run without a torque, byte
 *     for byte (m enters as - J11 m: adding 0 changes no rounding); a torque changes it.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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

int main(void)
{
	check_canonical();
	check_problems();
	check_simulate();
	return gb_test_done();
}
