/*
 * test_spec.c: job spec validation, the canonical form, canonical numbers, problems.
 *
 * Specs are written with single quotes for readability; gb_q() turns them into double
 * quotes before parsing. References: the rules of API.md and api.h (statuses, pointers,
 * canonical form), RFC 6901 (pointer escapes), strtod (round-trip of numbers).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "api/api.h"
#include "api/internal.h"
#include "core/version.h"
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

/* Parse a spec written with single quotes. */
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

#define SIM "'kind':'simulate',"
#define RK4 "'integrator':{'method':'rk4'"

static const bad_spec bad_specs[] = {
	/* a time in forcing periods: {"periods": n}, n >= 0, nothing else; only tau fields */
	{ "{'kind':'simulate','t_end':{'periods':-1}}", 422, "out-of-range", "/t_end/periods" },
	{ "{'kind':'simulate','t_end':{'periods':'300'}}", 422, "invalid-type", "/t_end/periods" },
	{ "{'kind':'simulate','t_end':{}}", 422, "missing-field", "/t_end/periods" },
	{ "{'kind':'simulate','transient':{'periods':1,'T':2}}", 422, "unknown-field",
	  "/transient/T" },
	{ "{'kind':'simulate','t_end':{'periods':1e9}}", 422, "out-of-range", "/t_end" },
	{ "{'kind':'bifurcation','transient_periods':{'periods':3}}", 422, "invalid-type",
	  "/transient_periods" },
	{"not json", 400, "invalid-json", ""},
	{"", 400, "invalid-json", ""},
	{"[1, 2]", 400, "invalid-json", ""},
	{"'simulate'", 400, "invalid-json", ""},
	{"{'kind':'simulate'} x", 400, "invalid-json", ""},
	{"{'kind':'simulate','kind':'simulate'}", 400, "invalid-json", ""},
	{"{" SIM "'model':{'k1':0,'k1':1}}", 400, "invalid-json", ""},
	{"{" SIM "'t_end':1e999}", 400, "invalid-json", ""},
	/* the error-targeted mode and the estimate */
	{"{" SIM "'integrator':{'error':1e-6,'method':'dopri5'}}", 422, "unknown-field",
	 "/integrator/method"},
	{"{" SIM "'integrator':{'error':1e-6,'rtol':1e-8}}", 422, "unknown-field",
	 "/integrator/rtol"},
	{"{" SIM "'integrator':{'error':0}}", 422, "out-of-range", "/integrator/error"},
	{"{" SIM "'integrator':{'error':1}}", 422, "out-of-range", "/integrator/error"},
	{"{" SIM "'integrator':{'error':'small'}}", 422, "invalid-type", "/integrator/error"},
	{"{" SIM "'integrator':{'method':'dopri5','estimate':'some'}}", 422, "out-of-range",
	 "/integrator/estimate"},
	{"{" SIM "'integrator':{'method':'dopri5','estimate':1}}", 422, "invalid-type",
	 "/integrator/estimate"},
	/* values the dynamics cannot take: refused at submission, not failed later */
	{"{" SIM "'initial':[1e300,3,0]}", 422, "out-of-range", "/initial/0"},
	{"{" SIM "'initial':[0,1e12,0]}", 422, "out-of-range", "/initial/1"},
	{"{" SIM "'initial':[0,3,-2e6]}", 422, "out-of-range", "/initial/2"},
	{"{" SIM "'model':{'gamma':1e308}}", 422, "invalid-physics", "/model/gamma"},
	{"{" SIM "'model':{'k2':1e7}}", 422, "invalid-physics", "/model/k2"},
	{"{" SIM "'t_end':NaN}", 400, "invalid-json", ""},
	{"{" SIM "'t_end':Infinity}", 400, "invalid-json", ""},
	{"{}", 422, "missing-field", "/kind"},
	{"{'model':{}}", 422, "missing-field", "/kind"},
	{"{'kind':3}", 422, "invalid-type", "/kind"},
	{"{'kind':'simulatE'}", 422, "unknown-kind", "/kind"},
	{"{'kind':'control'}", 422, "missing-field", "/strategy"},
	{"{'kind':'control','model':{},'strategy':3}", 422, "invalid-type", "/strategy"},
	{"{" SIM "'foo':1}", 422, "unknown-field", "/foo"},
	{"{'zzz':1,'aaa':2,'kind':'simulate'}", 422, "unknown-field", "/zzz"},
	{"{" SIM "'a/b':1}", 422, "unknown-field", "/a~1b"},
	{"{" SIM "'model':{'~x/':1}}", 422, "unknown-field", "/model/~0x~1"},
	{"{" SIM "'model':{'J44':1}}", 422, "unknown-field", "/model/J44"},
	{"{" SIM "'model':[]}", 422, "invalid-type", "/model"},
	{"{" SIM "'model':{'gamma':'2.7'}}", 422, "invalid-type", "/model/gamma"},
	{"{" SIM "'model':{'gamma':true}}", 422, "invalid-type", "/model/gamma"},
	{"{" SIM "'model':{'k1':-0.1}}", 422, "invalid-physics", "/model/k1"},
	{"{" SIM "'model':{'eta':0}}", 422, "invalid-physics", "/model/eta"},
	{"{" SIM "'model':{'J11':0.01}}", 422, "invalid-physics", "/model"},
	{"{" SIM "'model':{'J11':1,'J12':0,'J13':0,'J22':0.1,'J23':0,'J33':0.1}}",
	 422, "invalid-physics", "/model"},
	/* The model comes first, whatever the order in the document. */
	{"{" SIM "'t_end':-1,'model':{'k1':-1}}", 422, "invalid-physics", "/model/k1"},
	{"{" SIM "'initial':[1,3]}", 422, "invalid-type", "/initial"},
	{"{" SIM "'initial':[1,3,0,0]}", 422, "invalid-type", "/initial"},
	{"{" SIM "'initial':{'x':1}}", 422, "invalid-type", "/initial"},
	{"{" SIM "'initial':[1,3,'0']}", 422, "invalid-type", "/initial/2"},
	{"{" SIM "'initial':[null,3,0]}", 422, "invalid-type", "/initial/0"},
	{"{" SIM "'t_end':-5}", 422, "out-of-range", "/t_end"},
	{"{" SIM "'t_end':0}", 422, "out-of-range", "/t_end"},
	{"{" SIM "'t_end':1e8}", 422, "out-of-range", "/t_end"},
	{"{" SIM "'t_end':'10'}", 422, "invalid-type", "/t_end"},
	/* A default t_end of 20 T beyond the limit (eta tiny) still names t_end. */
	{"{" SIM "'model':{'eta':1e-7}}", 422, "out-of-range", "/t_end"},
	/* More section times than a result holds (T = 0.0628, 1.6e8 sections). */
	{"{" SIM "'model':{'eta':100},'t_end':1e7}", 422, "out-of-range", "/t_end"},
	{"{" SIM "'t_end':10,'transient':10}", 422, "out-of-range", "/transient"},
	{"{" SIM "'t_end':10,'transient':11}", 422, "out-of-range", "/transient"},
	{"{" SIM "'transient':-1}", 422, "out-of-range", "/transient"},
	{"{" SIM "'transient':2000}", 422, "out-of-range", "/transient"},
	{"{" SIM "'integrator':3}", 422, "invalid-type", "/integrator"},
	{"{" SIM "'integrator':{'method':'euler'}}", 422, "out-of-range", "/integrator/method"},
	{"{" SIM "'integrator':{'method':4}}", 422, "invalid-type", "/integrator/method"},
	{"{" SIM "'integrator':{'order':4}}", 422, "unknown-field", "/integrator/order"},
	{"{" SIM "'integrator':{'rtol':0}}", 422, "out-of-range", "/integrator/rtol"},
	{"{" SIM "'integrator':{'rtol':1e-15}}", 422, "out-of-range", "/integrator/rtol"},
	{"{" SIM "'integrator':{'rtol':0.5}}", 422, "out-of-range", "/integrator/rtol"},
	{"{" SIM "'integrator':{'rtol':'1e-8'}}", 422, "invalid-type", "/integrator/rtol"},
	{"{" SIM "'integrator':{'atol':-1e-9}}", 422, "out-of-range", "/integrator/atol"},
	{"{" SIM "'integrator':{'atol':0}}", 422, "out-of-range", "/integrator/atol"},
	{"{" SIM "'integrator':{'atol':2}}", 422, "out-of-range", "/integrator/atol"},
	{"{" SIM "'integrator':{'hmax':0}}", 422, "out-of-range", "/integrator/hmax"},
	{"{" SIM "'t_end':1e6,'integrator':{'hmax':1e-4}}", 422, "out-of-range",
	 "/integrator/hmax"},
	{"{" SIM "'integrator':{'h':0.01}}", 422, "unknown-field", "/integrator/h"},
	{"{" SIM "'integrator':{'method':'dopri5','h':0.01}}", 422, "unknown-field",
	 "/integrator/h"},
	{"{" SIM RK4 ",'rtol':1e-8}}", 422, "unknown-field", "/integrator/rtol"},
	{"{" SIM RK4 ",'hmax':1}}", 422, "unknown-field", "/integrator/hmax"},
	{"{" SIM RK4 ",'h':100}}", 422, "out-of-range", "/integrator/h"},
	{"{" SIM RK4 ",'h':0}}", 422, "out-of-range", "/integrator/h"},
	{"{" SIM RK4 ",'h':-0.1}}", 422, "out-of-range", "/integrator/h"},
	{"{" SIM "'t_end':1e7," RK4 ",'h':1e-3}}", 422, "out-of-range", "/integrator/h"},
	{"{" SIM "'output':{'max_points':1}}", 422, "out-of-range", "/output/max_points"},
	{"{" SIM "'output':{'max_points':1.5}}", 422, "invalid-type", "/output/max_points"},
	{"{" SIM "'output':{'max_points':1e20}}", 422, "out-of-range", "/output/max_points"},
	{"{" SIM "'output':{'max_points':100000000000000000000000}}", 422, "out-of-range",
	 "/output/max_points"},
	{"{" SIM "'output':{'max_points':1000001}}", 422, "out-of-range", "/output/max_points"},
	{"{" SIM "'output':{'max_points':'5'}}", 422, "invalid-type", "/output/max_points"},
	{"{" SIM "'output':{'points':5}}", 422, "unknown-field", "/output/points"},
	{"{" SIM "'output':5}", 422, "invalid-type", "/output"},
	/* output.spectrum (t_end 1e4 = 191 T: long enough for 8 segments of >= 12 T) */
	{"{" SIM "'t_end':1e4,'output':{'spectrum':5}}", 422, "invalid-type",
	 "/output/spectrum"},
	{"{" SIM "'t_end':1e4,'output':{'spectrum':{'window':'hann'}}}", 422,
	 "unknown-field", "/output/spectrum/window"},
	{"{" SIM "'t_end':1e4,'output':{'spectrum':{'component':3}}}", 422, "out-of-range",
	 "/output/spectrum/component"},
	{"{" SIM "'t_end':1e4,'output':{'spectrum':{'component':-1}}}", 422, "out-of-range",
	 "/output/spectrum/component"},
	{"{" SIM "'t_end':1e4,'output':{'spectrum':{'component':'beta'}}}", 422,
	 "invalid-type", "/output/spectrum/component"},
	{"{" SIM "'t_end':1e4,'output':{'spectrum':{'component':1.5}}}", 422, "invalid-type",
	 "/output/spectrum/component"},
	{"{" SIM "'t_end':1e4,'output':{'spectrum':{'segments':0}}}", 422, "out-of-range",
	 "/output/spectrum/segments"},
	{"{" SIM "'t_end':1e4,'output':{'spectrum':{'segments':5000}}}", 422, "out-of-range",
	 "/output/spectrum/segments"},
	{"{" SIM "'t_end':1e4,'output':{'spectrum':{'overlap':1}}}", 422, "out-of-range",
	 "/output/spectrum/overlap"},
	{"{" SIM "'t_end':1e4,'output':{'spectrum':{'overlap':-0.1}}}", 422, "out-of-range",
	 "/output/spectrum/overlap"},
	{"{" SIM "'t_end':1e4,'output':{'spectrum':{'overlap':'half'}}}", 422, "invalid-type",
	 "/output/spectrum/overlap"},
	{"{" SIM "'t_end':1e4,'output':{'spectrum':{'samples':0}}}", 422, "out-of-range",
	 "/output/spectrum/samples"},
	{"{" SIM "'t_end':1e4,'output':{'spectrum':{'samples':100}}}", 422, "out-of-range",
	 "/output/spectrum/samples"},
	{"{" SIM "'t_end':1e4,'output':{'spectrum':{'samples':8388608}}}", 422,
	 "out-of-range", "/output/spectrum/samples"},
	{"{" SIM "'t_end':1e4,'output':{'spectrum':{'samples':1e30}}}", 422, "out-of-range",
	 "/output/spectrum/samples"},
	/* 1000 samples over 191 T: 5.2 per period, fewer than 8 */
	{"{" SIM "'t_end':1e4,'output':{'spectrum':{'samples':1000}}}", 422, "out-of-range",
	 "/output/spectrum/samples"},
	{"{" SIM "'t_end':1e4,'output':{'spectrum':{'max_bins':4}}}", 422, "out-of-range",
	 "/output/spectrum/max_bins"},
	/* The default 20 T in 8 segments: 4.4 periods per segment, fewer than 12. */
	{"{" SIM "'output':{'spectrum':{}}}", 422, "out-of-range", "/output/spectrum/segments"},
	/* 64 segments of 191 T / 32.5: 5.9 periods each. */
	{"{" SIM "'t_end':1e4,'output':{'spectrum':{'segments':64}}}", 422, "out-of-range",
	 "/output/spectrum/segments"},
};

static void test_bad_specs(void)
{
	size_t i, n = sizeof bad_specs / sizeof bad_specs[0];

	GB_CHECK(n >= 30, "at least 30 bad specs (%zu)", n);
	for (i = 0; i < n; i++) {
		const bad_spec *b = &bad_specs[i];
		gb_problem p;
		json_t *doc;
		char *text;
		gb_job *job;

		memset(&p, 0, sizeof p);
		job = gb_parse_q(b->spec, &p);
		GB_CHECK(job == NULL, "bad spec %zu is rejected: %s", i, b->spec);
		gb_job_free(job);
		GB_CHECK(p.status == b->status, "spec %zu: status %d, want %d (%s)", i, p.status,
			 b->status, p.detail);
		GB_CHECK(strcmp(p.type, b->type) == 0, "spec %zu: type %s, want %s (%s)", i,
			 p.type, b->type, p.detail);
		GB_CHECK(strcmp(p.pointer, b->pointer) == 0, "spec %zu: pointer '%s', want '%s'",
			 i, p.pointer, b->pointer);
		GB_CHECK(p.detail[0] != '\0' && p.title[0] != '\0', "spec %zu: title and detail",
			 i);
		/* The problem document: valid JSON, pointer present exactly when non-empty. */
		text = gb_problem_json(&p, NULL);
		doc = text ? json_loads(text, 0, NULL) : NULL;
		GB_CHECK(doc != NULL, "spec %zu: problem document parses", i);
		GB_CHECK(json_integer_value(json_object_get(doc, "status")) == b->status,
			 "spec %zu: problem status", i);
		GB_CHECK((json_object_get(doc, "pointer") != NULL) == (b->pointer[0] != '\0'),
			 "spec %zu: pointer member present iff non-empty", i);
		json_decref(doc);
		free(text);
	}
}

/* Details that clients read: the kind messages, Jansson's line and column. */
static void test_details(void)
{
	gb_problem p;

	/* every kind of the contract runs now (control was the last "future" one) */
	gb_parse_q("{'kind':'frobnicate'}", &p);
	GB_CHECK(strstr(p.detail, "available: simulate") != NULL, "unknown kind lists kinds: %s",
		 p.detail);
	gb_parse_q("{'kind':\n  'simulate',]", &p);
	GB_CHECK(strstr(p.detail, "line 2") != NULL, "JSON error has line: %s", p.detail);
	gb_parse_q("{" SIM "'integrator':{'method':'rk5'}}", &p);
	GB_CHECK(strstr(p.detail, "rk4") && strstr(p.detail, "dopri5"),
		 "unknown method lists methods: %s", p.detail);
	gb_parse_q("{" SIM RK4 ",'rtol':1e-8}}", &p);
	GB_CHECK(strstr(p.detail, "does not apply to method rk4") != NULL,
		 "inapplicable field detail: %s", p.detail);
	gb_parse_q("{" SIM "'model':{'J11':0.01}}", &p);
	GB_CHECK(strstr(p.detail, "positive definite") != NULL, "physics detail: %s", p.detail);
	GB_CHECK(gb_job_parse(NULL, 0, &p) == NULL && p.status == 400, "NULL text is a 400");
}

/* The canonical text of a spec (malloc'd), or NULL when it does not parse. */
static char *gb_canon_of(const char *spec)
{
	gb_problem p;
	gb_job *job = gb_parse_q(spec, &p);
	char *s = NULL;

	if (job == NULL) {
		fprintf(stderr, "unexpected rejection of %s: %s %s\n", spec, p.pointer, p.detail);
		return NULL;
	}
	s = strdup(gb_job_canonical(job));
	GB_CHECK(strlen(s) == gb_job_canonical_len(job), "canonical length");
	gb_job_free(job);
	return s;
}

/* Keys strictly increasing (bytewise) in every object of v, at every level. */
static int gb_keys_sorted(json_t *v)
{
	const char *key, *prev = NULL;
	json_t *x;
	size_t i;

	if (json_is_array(v)) {
		json_array_foreach(v, i, x)
			if (!gb_keys_sorted(x))
				return 0;
		return 1;
	}
	if (!json_is_object(v))
		return 1;
	json_object_foreach(v, key, x) {
		if (prev != NULL && strcmp(prev, key) >= 0)
			return 0;
		if (!gb_keys_sorted(x))
			return 0;
		prev = key;
	}
	return 1;
}

/* Sorted, every default written, no whitespace, re-parses to itself. */
static void gb_check_canonical(const char *canon, int adaptive)
{
	json_t *doc = json_loads(canon, JSON_REJECT_DUPLICATES, NULL);
	json_t *model = json_object_get(doc, "model"), *integ = json_object_get(doc, "integrator");
	gb_problem p;
	gb_job *job;
	int i;

	GB_CHECK(doc != NULL, "canonical text is JSON: %s", canon);
	GB_CHECK(gb_keys_sorted(doc), "canonical keys sorted: %s", canon);
	GB_CHECK(strpbrk(canon, " \n\t\r") == NULL, "no whitespace: %s", canon);
	GB_CHECK(json_object_size(doc) == 7, "7 top-level fields");
	GB_CHECK(json_object_size(model) == GB_MODEL_NFIELDS, "all model fields");
	for (i = 0; i < GB_MODEL_NFIELDS; i++)
		GB_CHECK(json_is_number(json_object_get(model, gb_model_field_names[i])),
			 "model field %s written", gb_model_field_names[i]);
	GB_CHECK(json_array_size(json_object_get(doc, "initial")) == 3, "initial written");
	GB_CHECK(json_is_number(json_object_get(doc, "t_end")), "t_end written");
	GB_CHECK(json_is_number(json_object_get(doc, "transient")), "transient written");
	GB_CHECK(json_is_integer(json_object_get(json_object_get(doc, "output"), "max_points")),
		 "max_points written as an integer");
	if (json_object_get(integ, "error"))
		GB_CHECK(json_object_size(integ) == 1, "error-targeted integrator: error alone");
	else if (adaptive)
		GB_CHECK(json_object_get(integ, "rtol") && json_object_get(integ, "atol") &&
			 json_object_get(integ, "estimate") && !json_object_get(integ, "h"),
			 "adaptive integrator fields");
	else
		GB_CHECK(json_object_get(integ, "h") && json_object_get(integ, "estimate") &&
			 json_object_size(integ) == 3, "fixed-step integrator fields");
	json_decref(doc);
	job = gb_job_parse(canon, strlen(canon), &p);
	GB_CHECK(job != NULL, "canonical text is a valid spec");
	if (job != NULL)
		GB_CHECK(strcmp(gb_job_canonical(job), canon) == 0,
			 "canonical text re-parses to itself:\n  %s\n  %s", canon,
			 gb_job_canonical(job));
	gb_job_free(job);
}

/* The default spec's canonical text: a change to it changes every job id. */
static const char gb_default_canonical[] =
	"{\"initial\":[1,3,0],\"integrator\":{\"error\":1e-06},\"kind\":\"simulate\",\"model\":{\"J11\":0.4,\"J12\":0.11,"
	"\"J13\":0.13,\"J22\":0.37,\"J23\":0.12,\"J33\":0.35,\"eta\":0.12,\"gamma\":2.7,"
	"\"k1\":0.15,\"k2\":0.15},\"output\":{\"max_points\":2000},"
	"\"t_end\":1047.1975511965977,\"transient\":0}";

static void test_canonical(void)
{
	static const char *const same[] = {
		"{'kind':'simulate'}",
		"{'kind':'simulate','model':{'gamma':2.7}}",
		"{'model':{'gamma':2.70},'kind':'simulate'}",
		"{'kind':'simulate','model':{'gamma':27e-1}}",
		"{'kind':'simulate','model':{'gamma':0.27E+1}}",
		"{'kind':'simulate','initial':[1.0,3.0,0.0],'transient':0.0}",
		"{'kind':'simulate','initial':[1e0,0.3e1,-0.0]}",
		"{'output':{'max_points':2000.0},'kind':'simulate','integrator':{}}",
		"{'kind':'simulate','integrator':{'error':1e-6}}",
		"{'kind':'simulate','integrator':{'error':0.000001}}",
		"{'transient':0,'integrator':{'error':1e-6},"
		"'output':{'max_points':2000},'initial':[1,3,0],'kind':'simulate',"
		"'model':{'k2':0.15,'k1':0.15,'gamma':2.7,'eta':0.12,'J33':0.35,'J23':0.12,"
		"'J22':0.37,'J13':0.13,'J12':0.11,'J11':0.4},'t_end':1047.1975511965977}",
	};
	static const char *const differ[] = {
		"{'kind':'simulate','model':{'gamma':2.71}}",
		"{'kind':'simulate','initial':[1,3,1e-300]}",
		"{'kind':'simulate','t_end':1047.1975511965975}",
		"{'kind':'simulate','integrator':{'hmax':1}}",
		"{'kind':'simulate','integrator':{'method':'rk4'}}",
		"{'kind':'simulate','integrator':{'method':'dopri5'}}",
		"{'kind':'simulate','integrator':{'error':1e-7}}",
		"{'kind':'simulate','output':{'max_points':2001}}",
	};
	char *ref = gb_canon_of(same[0]), *c;
	size_t i;

	GB_CHECK(ref != NULL && strcmp(ref, gb_default_canonical) == 0,
		 "default canonical text:\n  got  %s\n  want %s", ref ? ref : "(null)",
		 gb_default_canonical);
	for (i = 0; ref != NULL && i < sizeof same / sizeof same[0]; i++) {
		c = gb_canon_of(same[i]);
		GB_CHECK(c != NULL && strcmp(c, ref) == 0, "same meaning, same text: %s\n  %s",
			 same[i], c ? c : "(null)");
		free(c);
	}
	for (i = 0; ref != NULL && i < sizeof differ / sizeof differ[0]; i++) {
		c = gb_canon_of(differ[i]);
		GB_CHECK(c != NULL && strcmp(c, ref) != 0, "other meaning, other text: %s",
			 differ[i]);
		if (c != NULL)
			gb_check_canonical(c, strstr(differ[i], "rk4") == NULL);
		free(c);
	}
	if (ref != NULL)
		gb_check_canonical(ref, 1);
	free(ref);

	c = gb_canon_of("{'kind':'simulate','integrator':{'method':'rk4','h':0.025}}");
	GB_CHECK(c != NULL && strstr(c, "\"integrator\":{\"estimate\":\"prefix\",\"h\":0.025,"
				     "\"method\":\"rk4\"}"),
		 "rk4 integrator: %s", c ? c : "(null)");
	free(c);
	for (i = 0; gb_stepper_names[i] != NULL; i++) {
		char spec[128];

		snprintf(spec, sizeof spec, "{'kind':'simulate','integrator':{'method':'%s'}}",
			 gb_stepper_names[i]);
		c = gb_canon_of(spec);
		GB_CHECK(c != NULL, "method %s parses", gb_stepper_names[i]);
		if (c != NULL)
			gb_check_canonical(c, gb_stepper_find(gb_stepper_names[i])->adaptive);
		free(c);
	}
	/* output.spectrum: written only when asked for, every field filled in. */
	c = gb_canon_of("{'kind':'simulate','t_end':1e4,'output':{'spectrum':{}}}");
	GB_CHECK(c != NULL && strstr(c, "\"output\":{\"max_points\":2000,\"spectrum\":"
				     "{\"component\":2,\"max_bins\":2048,\"overlap\":0.5,"
				     "\"samples\":65536,\"segments\":8}}"),
		 "spectrum defaults (256 per period over 191 T -> 65536): %s", c ? c : "(null)");
	if (c != NULL)
		gb_check_canonical(c, 1);
	ref = gb_canon_of("{'kind':'simulate','t_end':1e4,'output':{'spectrum':{'component':2,"
			  "'segments':8.0,'overlap':0.50,'samples':65536,'max_bins':2048}}}");
	GB_CHECK(c != NULL && ref != NULL && strcmp(c, ref) == 0,
		 "explicit spectrum defaults, same text");
	free(ref);
	ref = gb_canon_of("{'kind':'simulate','t_end':1e4}");
	GB_CHECK(c != NULL && ref != NULL && strcmp(c, ref) != 0 && !strstr(ref, "spectrum"),
		 "no spectrum, other text, no spectrum key");
	free(ref);
	free(c);
	c = gb_canon_of("{'kind':'simulate','t_end':1e4,'output':{'spectrum':{'component':0,"
			"'segments':1,'overlap':0,'samples':5000,'max_bins':16}}}");
	GB_CHECK(c != NULL && strstr(c, "\"spectrum\":{\"component\":0,\"max_bins\":16,"
				     "\"overlap\":0,\"samples\":5000,\"segments\":1}"),
		 "spectrum fields: %s", c ? c : "(null)");
	if (c != NULL)
		gb_check_canonical(c, 1);
	free(c);
	c = gb_canon_of("{'kind':'simulate','integrator':{'hmax':0.5}}");
	GB_CHECK(c != NULL && strstr(c, "{\"atol\":1e-12,\"estimate\":\"prefix\",\"hmax\":0.5,"
				     "\"method\""),
		 "hmax written when given: %s", c ? c : "(null)");
	free(c);
	c = gb_canon_of("{'kind':'simulate','integrator':{'method':'dop853','estimate':'full'}}");
	GB_CHECK(c != NULL && strstr(c, "\"estimate\":\"full\""), "estimate written: %s",
		 c ? c : "(null)");
	free(c);
	/* gamma within GB_MODEL_VALUE_MAX; k2 = 1e-20 exercises the exponent form. */
	c = gb_canon_of("{'kind':'simulate','model':{'gamma':1e6,'k1':0,'k2':1e-20},'t_end':1e7,"
			"'transient':5e-324}");
	GB_CHECK(c != NULL && strstr(c, "\"gamma\":1000000") && strstr(c, "\"k1\":0,") &&
		 strstr(c, "\"k2\":1e-20") &&
		 strstr(c, "\"t_end\":10000000,") && strstr(c, "\"transient\":5e-324}"),
		 "extreme values: %s", c ? c : "(null)");
	if (c != NULL)
		gb_check_canonical(c, 1);
	free(c);
}

static void test_id_input(void)
{
	gb_problem p;
	gb_job *job = gb_parse_q("{'kind':'simulate'}", &p);
	char *id = job ? gb_job_id_input(job) : NULL;
	char want[1024];

	snprintf(want, sizeof want, "%s\n%s", gb_default_canonical, gb_core_version());
	GB_CHECK(id != NULL && strcmp(id, want) == 0, "id input = canonical + \\n + version");
	GB_CHECK(job != NULL && strcmp(gb_job_kind(job), "simulate") == 0, "kind");
	GB_CHECK(gb_job_kinds[0] != NULL && strcmp(gb_job_kinds[0], "simulate") == 0,
		 "simulate is the first kind");
	free(id);
	gb_job_free(job);
	gb_job_free(NULL);  /* a no-op */
}

/* Canonical text of d, checked against want. */
static void gb_check_canon(double d, const char *want)
{
	char buf[32];
	int n = gb_canon_double(buf, sizeof buf, d);

	GB_CHECK(n == (int)strlen(want) && strcmp(buf, want) == 0,
		 "gb_canon_double(%.17g) = \"%s\", want \"%s\"", d, buf, want);
}

/* Significant digits of a %g text ("-1.25e-07" -> 3). */
static int gb_sig_digits(const char *s)
{
	int n = 0, lead = 1, trail = 0;

	for (; *s != '\0' && *s != 'e'; s++) {
		if (*s < '0' || *s > '9')
			continue;
		if (lead && *s == '0')
			continue;
		lead = 0;
		n++;
		trail = *s == '0' ? trail + 1 : 0;
	}
	return n - trail;
}

/* xorshift64*: a fixed sequence, so the test is the same on every run. */
static uint64_t gb_rand_next(uint64_t *s)
{
	*s ^= *s >> 12;
	*s ^= *s << 25;
	*s ^= *s >> 27;
	return *s * 2685821657736338717ULL;
}

/* Round-trip, JSON validity and shortness of gb_canon_double on d. */
static int gb_canon_ok(double d)
{
	char buf[32], shorter[400];
	int n = gb_canon_double(buf, sizeof buf, d), digits;
	json_t *j;
	double back;

	if (n <= 0 || n >= 32 || strtod(buf, NULL) != d)
		return 0;
	if (strchr(buf, 'n') || strchr(buf, 'N'))  /* inf, nan */
		return 0;
	j = json_loads(buf, JSON_DECODE_ANY, NULL);
	back = json_number_value(j);
	json_decref(j);
	if (j == NULL || back != d)
		return 0;
	digits = gb_sig_digits(buf);
	if (fabs(d) <= 9007199254740992.0 && d == floor(d))
		return strchr(buf, 'e') == NULL && strchr(buf, '.') == NULL;
	/* Shortest: one digit fewer does not read back. */
	if (digits > 1) {
		snprintf(shorter, sizeof shorter, "%.*g", digits - 1, d);
		if (strtod(shorter, NULL) == d)
			return 0;
	}
	return 1;
}

static void test_canon_double(void)
{
	uint64_t seed = 0x9E3779B97F4A7C15ULL, bits;
	int i, bad = 0, tried = 0;
	char buf[32];
	double d;

	gb_check_canon(0.1, "0.1");
	gb_check_canon(1.0 / 3.0, "0.3333333333333333");
	gb_check_canon(2.0 / 3.0, "0.6666666666666666");
	gb_check_canon(1e-300, "1e-300");
	gb_check_canon(5e-324, "5e-324");
	gb_check_canon(-0.0, "0");
	gb_check_canon(0.0, "0");
	gb_check_canon(1e20, "1e+20");
	gb_check_canon(-1e20, "-1e+20");
	gb_check_canon(9007199254740992.0, "9007199254740992");
	gb_check_canon(-9007199254740992.0, "-9007199254740992");
	gb_check_canon(1e15, "1000000000000000");
	gb_check_canon(123.0, "123");
	gb_check_canon(-1.5, "-1.5");
	gb_check_canon(2.7, "2.7");
	gb_check_canon(1e-5, "1e-05");
	gb_check_canon(1.7976931348623157e308, "1.7976931348623157e+308");
	gb_check_canon(0.1 + 0.2, "0.30000000000000004");
	GB_CHECK(gb_canon_double(buf, sizeof buf, NAN) < 0, "NaN refused");
	GB_CHECK(gb_canon_double(buf, sizeof buf, INFINITY) < 0 && buf[0] == '\0',
		 "inf refused, buffer empty");
	GB_CHECK(gb_canon_double(buf, 16, 1.0) < 0, "small buffer refused");

	/* Random bit patterns (every exponent) and random short decimals. */
	for (i = 0; i < 4000; i++) {
		bits = gb_rand_next(&seed);
		memcpy(&d, &bits, sizeof d);
		if (!isfinite(d))
			continue;
		tried++;
		if (!gb_canon_ok(d) && bad++ < 5)
			fprintf(stderr, "canon failed for %.17g\n", d);
	}
	for (i = 0; i < 2000; i++) {
		bits = gb_rand_next(&seed);
		d = (double)(int64_t)(bits % 2000001) / pow(10.0, (double)(bits >> 60));
		tried++;
		if (!gb_canon_ok(d) && bad++ < 5)
			fprintf(stderr, "canon failed for %.17g\n", d);
	}
	GB_CHECK(bad == 0 && tried > 5000, "%d of %d random doubles failed the round trip",
		 bad, tried);
}

/* A long non-ASCII unknown key: pointer and detail truncated, still valid UTF-8. */
static void test_long_key(void)
{
	char spec[2048] = "{\"kind\":\"simulate\",\"model\":{\"", *text;
	size_t n = strlen(spec);
	gb_problem p;
	json_t *doc;
	int i;

	for (i = 0; i < 300; i++) {
		memcpy(spec + n, i % 2 ? "\xc3\xa9" : "/~", 2);
		n += 2;
	}
	memcpy(spec + n, "\":1}}", 6);
	GB_CHECK(gb_job_parse(spec, strlen(spec), &p) == NULL && p.status == 422 &&
		 strcmp(p.type, "unknown-field") == 0, "long key rejected");
	GB_CHECK(strncmp(p.pointer, "/model/~1~0\xc3\xa9~1~0", 14) == 0, "escaped: %.20s",
		 p.pointer);
	text = gb_problem_json(&p, NULL);
	doc = text ? json_loads(text, 0, NULL) : NULL;
	GB_CHECK(doc != NULL, "problem document of a long key is valid JSON");
	json_decref(doc);
	free(text);
}

static void test_pointers_and_problems(void)
{
	char ptr[16], *text;
	gb_problem p;
	json_t *doc;

	gb_pointer_join(ptr, sizeof ptr, "/model", "a~b/c");
	GB_CHECK(strcmp(ptr, "/model/a~0b~1c") == 0, "RFC 6901 escapes: %s", ptr);
	gb_pointer_join(ptr, sizeof ptr, "/model", "abcdefg~");
	GB_CHECK(strcmp(ptr, "/model/abcdefg") == 0, "no half escape when truncated: %s", ptr);

	gb_problem_set(&p, 422, "out-of-range", NULL, "/t_end", "t_end = %g", -1.0);
	text = gb_problem_json(&p, "/v1/jobs");
	doc = text ? json_loads(text, 0, NULL) : NULL;
	GB_CHECK(doc && strcmp(json_string_value(json_object_get(doc, "type")),
			       "https://gimbal.invalid/problems/out-of-range") == 0, "type URI");
	GB_CHECK(doc && strcmp(json_string_value(json_object_get(doc, "title")),
			       "Value out of range") == 0, "default title");
	GB_CHECK(doc && strcmp(json_string_value(json_object_get(doc, "instance")),
			       "/v1/jobs") == 0, "instance");
	GB_CHECK(doc && strcmp(json_string_value(json_object_get(doc, "pointer")),
			       "/t_end") == 0, "pointer");
	json_decref(doc);
	free(text);

	/* A detail cut inside a multi-byte character still encodes. */
	memset(&p, 0, sizeof p);
	gb_problem_set(&p, 422, "unknown-field", "Unknown field", "", "%0510d\xc3\xa9\xc3\xa9", 0);
	text = gb_problem_json(&p, NULL);
	GB_CHECK(text != NULL && strlen(p.detail) == 510, "truncated UTF-8 repaired (%zu)",
		 strlen(p.detail));
	free(text);
	memcpy(p.detail, "bad \xff byte", 11);
	text = gb_problem_json(&p, NULL);
	GB_CHECK(text != NULL && strstr(text, "bad ? byte"), "invalid byte replaced");
	free(text);
	GB_CHECK(gb_problem_set(NULL, 500, "job-failed", NULL, NULL, "x") == 500,
		 "gb_problem_set(NULL) returns the status");
}

/*
 * Times in forcing periods (README, "Time"): {"periods": n} is the same spec as n T in tau,
 * n 2 pi / eta as README computes it (300 T = 15707.963267948966, 320 T =
 * 16755.160819145562), so the same canonical text and job id; the model's own eta
 * counts, and a torque's t_on takes it too.
 */
static void test_periods(void)
{
	static const char *const pairs[][2] = {
		{ "{'kind':'simulate','transient':{'periods':300},'t_end':{'periods':320}}",
		  "{'kind':'simulate','transient':15707.963267948966,'t_end':16755.160819145562}" },
		{ "{'kind':'simulate','t_end':{'periods':20}}", "{'kind':'simulate'}" },
		{ "{'kind':'simulate','model':{'eta':0.2},'t_end':{'periods':7.5}}",
		  "{'kind':'simulate','model':{'eta':0.2},'t_end':235.61944901923445}" },
		{ "{'kind':'simulate','model':{'torque':{'type':'constant','value':0.1,"
		  "'t_on':{'periods':2}}}}",
		  "{'kind':'simulate','model':{'torque':{'type':'constant','value':0.1,"
		  "'t_on':104.71975511965978}}}" },
	};
	size_t i;

	for (i = 0; i < sizeof pairs / sizeof pairs[0]; i++) {
		char *a = gb_canon_of(pairs[i][0]), *b = gb_canon_of(pairs[i][1]);

		GB_CHECK(a != NULL && b != NULL && strcmp(a, b) == 0,
			 "periods = tau, one canonical text:\n  %s\n  %s", a ? a : "(null)",
			 b ? b : "(null)");
		free(a);
		free(b);
	}
	/* and the value: 7.5 periods at eta 0.2 = 7.5 x 2 pi / 0.2 to the last bit */
	GB_CHECK_REL(7.5 * 2 * M_PI / 0.2, 235.61944901923445, 0, "the reference tau");
}

int main(void)
{
	test_bad_specs();
	test_periods();
	test_details();
	test_canonical();
	test_id_input();
	test_canon_double();
	test_pointers_and_problems();
	test_long_key();
	return gb_test_done();
}
