/*
 * test_ihb.c: the ihb kind through the api.
 *   - bad specs, each with its status and JSON pointer;
 *   - canonical text: written defaults and key order do not matter; another q is another
 *     job;
 *   - a run at gamma = 2.9 from (-2, -3, -2), N = 128 given: the fields are there, beta on
 *     the section is wrapped into (-pi, pi], the section matches the shooting method's
 *     job within the reported truncation_error, the coefficient arrays hold 2 N + 1
 *     values, and Hill's stability equals the monodromy's;
 *   - continuation (shooting, R- at gamma = 3.05 from (1, 3, 0), gamma in [3.0, 3.1], up
 *     to 2T): the branch's fields, one period doubling whose multiplier is within 1e-6 of
 *     -1 and whose gamma is within 1.5e-3 of the scan's 3.084 (tests/figures/REPORT.md),
 *     switched onto a 2T branch (winding -2) that starts at it; the bad continuation
 *     specs and its canonical defaults.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "api/api.h"
#include "tests/test.h"

static const char *q(const char *s)
{
	static char buf[4096];
	size_t i;

	for (i = 0; s[i] != '\0' && i + 1 < sizeof buf; i++)
		buf[i] = s[i] == '\'' ? '"' : s[i];
	buf[i] = '\0';
	return buf;
}

static const struct { const char *spec; const char *pointer; } bads[] = {
	{"{'kind':'ihb','q':0}", "/q"},
	{"{'kind':'ihb','harmonics':0}", "/harmonics"},
	{"{'kind':'ihb','harmonics':5000}", "/harmonics"},
	{"{'kind':'ihb','method':'galerkin'}", "/method"},
	{"{'kind':'ihb','winding':0.5}", "/winding"},
	{"{'kind':'ihb','tol':0}", "/tol"},
	{"{'kind':'ihb','truncation_tol':2}", "/truncation_tol"},
	{"{'kind':'ihb','coefficients':{'x1':[1,2],'x2':[1,2]}}", "/coefficients/x1"},
	{"{'kind':'ihb','coefficients':{'x1':[1,2,3],'x2':[1]}}", "/coefficients/x2"},
	{"{'kind':'ihb','coefficients':{'x1':[1,2,'a'],'x2':[1,2,3]}}", "/coefficients/x1/2"},
	{"{'kind':'ihb','method':'shooting','coefficients':{'x1':[0],'x2':[0]}}",
	 "/coefficients"},
	{"{'kind':'ihb','initial':[1,2]}", "/initial"},
	{"{'kind':'ihb','foo':1}", "/foo"},
	{"{'kind':'ihb','continuation':{'from':2,'to':1}}", "/continuation/to"},
	{"{'kind':'ihb','continuation':{'from':2}}", "/continuation/to"},
	{"{'kind':'ihb','continuation':{'to':2}}", "/continuation/from"},
	{"{'kind':'ihb','continuation':{'from':2.8,'to':3}}", "/continuation/from"},
	{"{'kind':'ihb','continuation':{'parameter':'mass','from':2,'to':3}}",
	 "/continuation/parameter"},
	{"{'kind':'ihb','continuation':{'from':2,'to':3,'max_points':1}}",
	 "/continuation/max_points"},
	{"{'kind':'ihb','continuation':{'from':2,'to':3,'max_period':17}}",
	 "/continuation/max_period"},
	{"{'kind':'ihb','continuation':{'from':2,'to':3,'step':1}}", "/continuation/step"},
	{"{'kind':'ihb','continuation':{'from':2,'to':3,'max_step':0}}",
	 "/continuation/max_step"},
	{"{'kind':'ihb','continuation':{'from':2,'to':3,'max_step':2}}",
	 "/continuation/max_step"},
	{"{'kind':'ihb','continuation':[]}", "/continuation"},
	{"{'kind':'ihb','continuation':{'from':2,'to':3,'on':'galerkin'}}", "/continuation/on"},
	{"{'kind':'ihb','method':'shooting','continuation':{'from':2,'to':3,'on':'ihb'}}",
	 "/continuation/on"},
	{"{'kind':'ihb','model':{'eta':0.12},'continuation':{'parameter':'eta','from':0.1,"
	 "'to':0.2,'on':'ihb'}}", "/continuation/parameter"},
};

static json_t *run(const char *spec)
{
	gb_problem p;
	gb_job *job = gb_job_parse(spec, strlen(spec), &p);
	char *text = NULL;
	size_t len = 0;
	json_t *doc = NULL;

	GB_CHECK(job != NULL, "parse %s: %s", spec, job ? "" : p.detail);
	if (job == NULL)
		return NULL;
	GB_CHECK(gb_job_run(job, NULL, NULL, &text, &len, &p) == GB_OK, "run: %s", p.detail);
	if (text != NULL)
		doc = json_loadb(text, len, 0, NULL);
	free(text);
	gb_job_free(job);
	return doc;
}

/*
 * "on": "ihb": R- at N = 128 over [3.078, 3.09] from gamma 3.08: one period doubling,
 * within 1e-3 of the shooting continuation's 3.0842 (test_ihb_cont: 3.08422642; N = 128
 * measured 3.08401), unstable beyond it; "on" is in the canonical text.
 */
static void test_continuation_ihb(void)
{
	json_t *r = run(q("{'kind':'ihb','model':{'gamma':3.08},'harmonics':128,"
			  "'initial':[1,3,0],'max_points':3,'continuation':{'from':3.078,"
			  "'to':3.09,'on':'ihb'}}"));
	json_t *bifs, *f, *st, *m;
	double g;

	if (r == NULL)
		return;
	bifs = json_object_get(r, "bifurcations");
	f = json_array_get(bifs, 0);
	g = json_number_value(json_object_get(f, "parameter"));
	printf("ihb continuation on the ihb equations: %zu bifurcations, the first %s at %.8f\n",
	       json_array_size(bifs), json_string_value(json_object_get(f, "type")), g);
	GB_CHECK(json_array_size(bifs) == 1 &&
		 strcmp(json_string_value(json_object_get(f, "type")), "period_doubling") == 0,
		 "one period doubling");
	GB_CHECK_ABS(g, 3.0842, 1e-3, "period doubling on the ihb equations");
	GB_CHECK(json_array_size(json_object_get(r, "branches")) == 0, "no switching");
	st = json_object_get(json_object_get(r, "branch"), "stable");
	GB_CHECK(json_is_true(json_array_get(st, 0)) &&
		 json_is_false(json_array_get(st, json_array_size(st) - 1)),
		 "stable below, unstable above");
	m = json_object_get(json_object_get(json_object_get(r, "accuracy"), "continuation"),
			    "method");
	GB_CHECK(m != NULL && strstr(json_string_value(m), "IHB equations") != NULL,
		 "the method says ihb");
	json_decref(r);
}

static void test_continuation(void)
{
	json_t *r = run(q("{'kind':'ihb','method':'shooting','model':{'gamma':3.05},"
			  "'initial':[1,3,0],'max_points':3,'continuation':{'from':3.0,'to':3.1,"
			  "'max_period':2}}"));
	json_t *br, *bifs, *brs, *f = NULL;
	size_t k, n;

	if (r == NULL)
		return;
	br = json_object_get(r, "branch");
	bifs = json_object_get(r, "bifurcations");
	brs = json_object_get(r, "branches");
	n = json_array_size(json_object_get(br, "parameter"));
	GB_CHECK(n >= 3 && json_array_size(json_object_get(br, "section")) == n &&
		 json_array_size(json_object_get(br, "stable")) == n &&
		 json_array_size(json_object_get(br, "multipliers")) == n &&
		 json_array_size(json_object_get(br, "max_multiplier")) == n,
		 "branch arrays of one length (%zu)", n);
	GB_CHECK(json_integer_value(json_object_get(br, "winding")) == -1 &&
		 json_integer_value(json_object_get(br, "q")) == 1, "1T, winding -1");
	for (k = 0; k < json_array_size(bifs); k++)
		if (strcmp(json_string_value(json_object_get(json_array_get(bifs, k), "type")),
			   "period_doubling") == 0 &&
		    json_integer_value(json_object_get(json_array_get(bifs, k), "branch")) == 0)
			f = json_array_get(bifs, k);
	GB_CHECK(f != NULL, "a period doubling on the first branch");
	if (f != NULL) {
		json_t *mu = json_object_get(f, "multiplier");
		double g = json_number_value(json_object_get(f, "parameter"));

		printf("continuation: period doubling at gamma %.8f, mu %.12f\n", g,
		       json_number_value(json_array_get(mu, 0)));
		GB_CHECK_ABS(json_number_value(json_array_get(mu, 0)), -1.0, 1e-6, "mu against -1");
		GB_CHECK_ABS(g, 3.084, 1.5e-3, "gamma against the scan");
		GB_CHECK(json_integer_value(json_object_get(f, "switched_to")) == 1,
			 "switched to branches[0]");
		GB_CHECK(json_array_size(brs) == 1 &&
			 json_integer_value(json_object_get(json_array_get(brs, 0), "q")) == 2 &&
			 json_integer_value(json_object_get(json_array_get(brs, 0), "winding")) == -2 &&
			 json_number_value(json_array_get(json_object_get(json_array_get(brs, 0),
									  "parameter"), 0)) == g,
			 "the 2T branch from the period doubling");
	}
	json_decref(r);
}

/*
 * "max_step": the largest arclength step reaches the core: R- from gamma 2.9 over
 * [2.87, 3.0] (shooting, 1T only) takes more points with 0.01 than with the default 0.05
 * (measured 71 against 61), and the fold is on both; the default is left out of the
 * canonical text (so the ids of continuation jobs from before the field stay), 0.01 is
 * written.
 */
static void test_max_step(void)
{
#define GB_MS_BASE "{'kind':'ihb','method':'shooting','model':{'gamma':2.9}," \
	"'q':1,'continuation':{'from':2.87,'to':3.0,'max_period':1%s}}"
	char spec[3][512];
	gb_job *job[3];
	json_t *r[2];
	gb_problem p;
	int k;

	snprintf(spec[0], sizeof spec[0], GB_MS_BASE, "");
	snprintf(spec[1], sizeof spec[1], GB_MS_BASE, ",'max_step':0.05");
	snprintf(spec[2], sizeof spec[2], GB_MS_BASE, ",'max_step':0.01");
	for (k = 0; k < 3; k++) {
		const char *t = q(spec[k]);

		job[k] = gb_job_parse(t, strlen(t), &p);
		GB_CHECK(job[k] != NULL, "parse %s: %s", spec[k], job[k] ? "" : p.detail);
	}
	if (job[0] && job[1] && job[2]) {
		GB_CHECK(strcmp(gb_job_canonical(job[0]), gb_job_canonical(job[1])) == 0 &&
			 strstr(gb_job_canonical(job[0]), "max_step") == NULL,
			 "the default max_step is not written: %s", gb_job_canonical(job[1]));
		GB_CHECK(strstr(gb_job_canonical(job[2]), "\"max_step\":0.01,") != NULL,
			 "max_step 0.01 written: %s", gb_job_canonical(job[2]));
	}
	for (k = 0; k < 3; k++)
		gb_job_free(job[k]);
	r[0] = run(q(spec[0]));
	r[1] = run(q(spec[2]));
	if (r[0] && r[1]) {
		json_t *b0 = json_object_get(r[0], "branch"), *b1 = json_object_get(r[1], "branch");
		json_int_t n0 = json_integer_value(json_object_get(b0, "points"));
		json_int_t n1 = json_integer_value(json_object_get(b1, "points"));

		GB_CHECK(n1 > n0 && n0 > 10, "max_step 0.01: %lld points, default: %lld",
			 (long long)n1, (long long)n0);
		GB_CHECK(json_array_size(json_object_get(r[0], "bifurcations")) >= 1 &&
			 json_array_size(json_object_get(r[1], "bifurcations")) >= 1,
			 "the fold on both branches");
	}
	json_decref(r[0]);
	json_decref(r[1]);
}

int main(void)
{
	size_t i;
	gb_problem p;
	json_t *a, *b, *sec, *ssec;
	const char *s1 = "{'kind':'ihb','model':{'gamma':2.9},'initial':[-2,-3,-2],'harmonics':128,"
			 "'max_points':5,'hill_harmonics':48}";
	double te, d = 0;
	int k;

	test_max_step();
	for (i = 0; i < sizeof bads / sizeof bads[0]; i++) {
		const char *t = q(bads[i].spec);
		gb_job *job = gb_job_parse(t, strlen(t), &p);

		GB_CHECK(job == NULL && p.status == 422 && strcmp(p.pointer, bads[i].pointer) == 0,
			 "%s: want 422 at %s, got %d at %s (%s)", bads[i].spec, bads[i].pointer,
			 job ? 0 : p.status, job ? "" : p.pointer, job ? "" : p.detail);
		gb_job_free(job);
	}
	{
		const char *x = "{\"kind\":\"ihb\",\"q\":1}";
		const char *y = "{\"tol\":1e-10,\"q\":1,\"kind\":\"ihb\",\"transient_periods\":300}";
		const char *z = "{\"kind\":\"ihb\",\"q\":2}";
		gb_job *jx = gb_job_parse(x, strlen(x), &p), *jy = gb_job_parse(y, strlen(y), &p),
		       *jz = gb_job_parse(z, strlen(z), &p);

		GB_CHECK(jx && jy && jz, "parse canonical specs");
		if (jx && jy && jz) {
			GB_CHECK(strcmp(gb_job_canonical(jx), gb_job_canonical(jy)) == 0,
				 "defaults written: one job (%s / %s)", gb_job_canonical(jx),
				 gb_job_canonical(jy));
			GB_CHECK(strcmp(gb_job_canonical(jx), gb_job_canonical(jz)) != 0,
				 "another q, another job");
			{
				/* The server re-reads the canonical text: it must parse. */
				const char *c = gb_job_canonical(jx);
				gb_job *jc = gb_job_parse(c, strlen(c), &p);

				GB_CHECK(jc != NULL, "the canonical text parses again: %s (%s)", c,
					 jc ? "" : p.detail);
				gb_job_free(jc);
			}
		}
		gb_job_free(jx);
		gb_job_free(jy);
		gb_job_free(jz);
	}
	{
		const char *x = "{\"kind\":\"ihb\",\"continuation\":{\"from\":2,\"to\":3}}";
		const char *y = "{\"kind\":\"ihb\",\"continuation\":{\"to\":3,\"from\":2,"
				"\"parameter\":\"gamma\",\"max_points\":200,\"max_period\":4}}";
		const char *z = "{\"kind\":\"ihb\",\"continuation\":{\"from\":2,\"to\":3.1}}";
		gb_job *jx = gb_job_parse(x, strlen(x), &p), *jy = gb_job_parse(y, strlen(y), &p),
		       *jz = gb_job_parse(z, strlen(z), &p);

		GB_CHECK(jx && jy && jz, "parse continuation specs");
		if (jx && jy && jz) {
			GB_CHECK(strcmp(gb_job_canonical(jx), gb_job_canonical(jy)) == 0,
				 "continuation defaults written: one job (%s / %s)",
				 gb_job_canonical(jx), gb_job_canonical(jy));
			GB_CHECK(strcmp(gb_job_canonical(jx), gb_job_canonical(jz)) != 0,
				 "another bound, another job");
			GB_CHECK(strstr(gb_job_canonical(jx), "\"on\"") == NULL,
				 "on shooting (the default) not in the canonical text");
		}
		gb_job_free(jx);
		gb_job_free(jy);
		gb_job_free(jz);
	}
	test_continuation();
	test_continuation_ihb();
	a = run(q(s1));
	b = run(q("{'kind':'ihb','method':'shooting','model':{'gamma':2.9},'initial':[-2,-3,-2],"
		  "'max_points':5}"));
	GB_CHECK(a != NULL && b != NULL, "both ran");
	if (a == NULL || b == NULL)
		return gb_test_done();
	GB_CHECK(json_integer_value(json_object_get(a, "winding")) == 1, "winding +1");
	GB_CHECK(json_array_size(json_object_get(json_object_get(a, "coefficients"), "x3")) ==
		 257, "2 N + 1 coefficients");
	GB_CHECK(json_array_size(json_object_get(json_object_get(a, "orbit"), "x")) == 5,
		 "max_points orbit samples");
	GB_CHECK(json_is_true(json_object_get(a, "stable")) &&
		 json_is_true(json_object_get(a, "hill_stable")) &&
		 json_is_true(json_object_get(b, "stable")), "stable by monodromy, Hill, shooting");
	GB_CHECK(json_array_size(json_object_get(a, "floquet_multipliers")) == 3 &&
		 json_array_size(json_object_get(a, "hill")) == 3, "three multipliers each");
	sec = json_array_get(json_object_get(a, "section"), 0);
	ssec = json_array_get(json_object_get(b, "section"), 0);
	te = json_real_value(json_object_get(a, "truncation_error"));
	for (k = 0; k < 3; k++)
		d = fmax(d, fabs(json_number_value(json_array_get(sec, (size_t)k)) -
				 json_number_value(json_array_get(ssec, (size_t)k))));
	printf("N = 128: |ihb - shooting| on the section %.3g, truncation_error %.3g\n", d, te);
	GB_CHECK(d <= te, "ihb within its truncation_error of shooting (%.3g > %.3g)", d, te);
	GB_CHECK(fabs(json_number_value(json_array_get(sec, 1))) <= M_PI, "beta wrapped");
	json_decref(a);
	json_decref(b);
	return gb_test_done();
}
