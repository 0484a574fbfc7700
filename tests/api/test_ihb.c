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
#include "api/internal.h"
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
	{"{'kind':'ihb','coefficients':{'x1':[1],'x2':[1],'x3':'a'}}", "/coefficients/x3"},
	{"{'kind':'ihb','coefficients':{'x1':[1],'x2':[1],'x3':[0]}}", "/coefficients/x3"},
	{"{'kind':'ihb','coefficients':{'x1':[1],'x2':[1],'x4':[0]}}", "/coefficients/x4"},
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

/* The max-norm distance of two section arrays of q states (beta modulo 2 pi). */
static double sec_dist(json_t *a, json_t *b)
{
	double d = 0;
	size_t n, k;

	for (n = 0; n < json_array_size(a); n++)
		for (k = 0; k < 3; k++) {
			double e = json_number_value(json_array_get(json_array_get(a, n), k)) -
				   json_number_value(json_array_get(json_array_get(b, n), k));

			d = fmax(d, fabs(k == 1 ? remainder(e, 2 * M_PI) : e));
		}
	return d;
}

static double num(json_t *o, const char *k)
{
	return json_number_value(json_object_get(o, k));
}

/* The job's 422 refusal: its pointer, or "" when it ran. */
static const char *refused(const char *spec, char *detail, size_t n)
{
	static char ptr[512];
	gb_problem p;
	gb_job *job = gb_job_parse(spec, strlen(spec), &p);
	char *text = NULL;
	size_t len = 0;

	ptr[0] = '\0';
	detail[0] = '\0';
	if (job == NULL)
		return "parse";
	if (gb_job_run(job, NULL, NULL, &text, &len, &p) != GB_OK && p.status == 422) {
		snprintf(ptr, sizeof ptr, "%s", p.pointer);
		snprintf(detail, n, "%s", p.detail);
	} else if (text == NULL) {
		snprintf(ptr, sizeof ptr, "status %d", p.status);
	}
	free(text);
	gb_job_free(job);
	return ptr;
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
	{
		/* Its error: the same doubling on the shooting equations (test_ihb_cont:
		 * 3.08422642). */
		double gs = num(f, "parameter_shooting"), ge = num(f, "parameter_error");

		printf("  parameter_shooting %.8f, parameter_error %.3g\n", gs, ge);
		GB_CHECK_ABS(gs, 3.08422642, 1e-6, "the shooting check of the doubling");
		GB_CHECK(fabs(ge - fabs(g - gs)) <= 1e-15 && ge <= 1e-3,
			 "parameter_error %.3g = |gamma - gamma_shooting|", ge);
	}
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

/*
 * Issue 10, the quoted specs, each against shooting (the method's own job, Newton to
 * 1e-10 on the q T map):
 *   - gamma 3.059, q 2 from (0, 0, 0.6), guess shooting, automatic N: the stable 2T orbit
 *     (before: the unstable 1T traversed twice, mu 1.537): two distinct section points,
 *     within truncation_error + 1e-8 of shooting's, mu_1 within 1e-6;
 *   - the same with harmonics 64 given: refused (422 at /guess, the 1T traversed twice);
 *   - gamma 2.7, q 2 from (1, 3, 0), truncation_tol 1e-3 (before: no convergence at
 *     N = 96): the 2T orbit within truncation_error + 1e-8;
 *   - the 1T orbits at 3.03 (R-, from (-2, -3, -2)) and the unstable 1T at 2.7 (guess
 *     shooting), truncation_tol 1e-7: truncation_error <= 1e-7 and the section within it
 *     of shooting's; the monodromy's multipliers within their multiplier_error (+ 1e-8)
 *     of shooting's, Hill's within hill_error + 1e-8, and floquet_multipliers trusted;
 *     the 2T orbits' Hill matrices under-resolved: hill null, hill_resolved false.
 */
static void test_issue10(void)
{
	static const struct {
		const char *ihb, *sh;
		double tt;
		int q;
	} cs[] = {
		{ "{'kind':'ihb','model':{'gamma':3.059},'q':2,'initial':[0,0,0.6],"
		  "'guess':'shooting','max_points':4}",
		  "{'kind':'ihb','method':'shooting','model':{'gamma':3.059},'q':2,"
		  "'initial':[0,0,0.6],'max_points':4}", 1e-6, 2 },
		{ "{'kind':'ihb','model':{'gamma':2.7},'q':2,'initial':[1,3,0],"
		  "'truncation_tol':1e-3,'max_points':4}",
		  "{'kind':'ihb','method':'shooting','model':{'gamma':2.7},'q':2,"
		  "'initial':[1,3,0],'max_points':4}", 1e-3, 2 },
		{ "{'kind':'ihb','model':{'gamma':3.03},'initial':[-2,-3,-2],"
		  "'truncation_tol':1e-7,'max_points':4}",
		  "{'kind':'ihb','method':'shooting','model':{'gamma':3.03},"
		  "'initial':[-2,-3,-2],'max_points':4}", 1e-7, 1 },
		{ "{'kind':'ihb','model':{'gamma':2.7},'initial':[1,3,0],'guess':'shooting',"
		  "'truncation_tol':1e-7,'max_points':4}",
		  "{'kind':'ihb','method':'shooting','model':{'gamma':2.7},"
		  "'initial':[1,3,0],'max_points':4}", 1e-7, 1 },
	};
	char detail[512];
	const char *ptr;
	size_t i;

	for (i = 0; i < sizeof cs / sizeof cs[0]; i++) {
		json_t *a = run(q(cs[i].ihb)), *b = run(q(cs[i].sh)), *acc, *sa, *sb;
		double te, d, dm, dh, me, he;
		int k;

		if (a == NULL || b == NULL) {
			json_decref(a);
			json_decref(b);
			continue;
		}
		acc = json_object_get(a, "accuracy");
		sa = json_object_get(a, "section");
		sb = json_object_get(b, "section");
		te = num(a, "truncation_error");
		d = sec_dist(sa, sb);
		me = num(acc, "multiplier_error");
		he = num(acc, "hill_error");
		dm = dh = 0;
		for (k = 0; k < 3; k++) {
			json_t *x = json_array_get(json_object_get(a, "floquet_multipliers"), k),
			       *h = json_array_get(json_object_get(a, "hill"), k),
			       *y = json_array_get(json_object_get(b, "floquet_multipliers"), k);
			double yr = json_number_value(json_array_get(y, 0)),
			       yi = json_number_value(json_array_get(y, 1));

			dm = fmax(dm, hypot(json_number_value(json_array_get(x, 0)) - yr,
					    json_number_value(json_array_get(x, 1)) - yi));
			dh = fmax(dh, hypot(json_number_value(json_array_get(h, 0)) - yr,
					    json_number_value(json_array_get(h, 1)) - yi));
		}
		printf("issue 10 case %zu: N = %lld, |ihb - shooting| %.3g, truncation_error %.3g, "
		       "|mu - shooting| %.3g (multiplier_error %.3g), |hill - shooting| %.3g "
		       "(hill_error %.3g)\n", i,
		       (long long)json_integer_value(json_object_get(acc, "harmonics")), d, te, dm,
		       me, dh, he);
		GB_CHECK(json_array_size(sa) == (size_t)cs[i].q, "case %zu: q section points", i);
		if (cs[i].q == 2)
			GB_CHECK(fabs(json_number_value(json_array_get(json_array_get(sa, 0), 0)) -
				      json_number_value(json_array_get(json_array_get(sa, 1), 0))) >
					 1e-3, "case %zu: two distinct section points (a 2T orbit)", i);
		GB_CHECK(te <= cs[i].tt, "case %zu: truncation_error %.3g <= %.3g", i, te, cs[i].tt);
		GB_CHECK(d <= te + 1e-8, "case %zu: the section within truncation_error of "
			 "shooting (%.3g > %.3g)", i, d, te);
		GB_CHECK(dm <= me + 1e-8, "case %zu: multipliers within multiplier_error of "
			 "shooting (%.3g > %.3g)", i, dm, me);
		if (cs[i].q == 2) {
			/* the 2T orbits: Hill's matrix at the default 96 harmonics fails
			 * Liouville's check (defect 0.4-0.9): no Hill multipliers */
			json_t *lv = json_object_get(acc, "hill_liouville_defect");

			GB_CHECK(json_is_false(json_object_get(acc, "hill_resolved")) &&
				 json_is_null(json_object_get(a, "hill")) &&
				 json_is_null(json_object_get(a, "hill_stable")) &&
				 json_is_null(json_object_get(acc, "hill_error")) &&
				 (json_is_null(lv) || json_number_value(lv) > 1e-2),
				 "case %zu: Hill unresolved, reported as such", i);
		} else {
			GB_CHECK(json_is_true(json_object_get(acc, "hill_resolved")) &&
				 num(acc, "hill_liouville_defect") <= 2e-2 &&
				 dh <= he + 1e-8, "case %zu: Hill resolved, within hill_error of "
				 "shooting (%.3g > %.3g)", i, dh, he);
		}
		GB_CHECK(strcmp(json_string_value(json_object_get(acc, "multipliers_trusted")),
				"floquet_multipliers") == 0, "case %zu: the monodromy trusted", i);
		json_decref(a);
		json_decref(b);
	}
	ptr = refused(q("{'kind':'ihb','model':{'gamma':3.059},'q':2,'initial':[0,0,0.6],"
			"'harmonics':64,'max_points':4}"), detail, sizeof detail);
	printf("issue 10, harmonics 64 given: refused at %s: %s\n", ptr, detail);
	GB_CHECK(strcmp(ptr, "/guess") == 0 && strstr(detail, "1 T orbit traversed 2 times"),
		 "the 1T orbit traversed twice refused at /guess (%s: %s)", ptr, detail);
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
			 "'max_points':5,'hill_harmonics':64}";
	double te, d = 0;
	int k;

	test_max_step();
	{
		/* Every type the api layer sets has a title of its own (the server's set
		 * theirs where they answer). */
		static const char *const types[] = { "invalid-json", "unknown-field",
			"invalid-type", "out-of-range", "invalid-physics", "missing-field",
			"unknown-kind", "invalid-combination", "job-failed", "cancelled",
			"out-of-memory" };

		for (i = 0; i < sizeof types / sizeof types[0]; i++)
			GB_CHECK(strcmp(gb_problem_title(types[i]), "Error") != 0,
				 "problem type %s has no title", types[i]);
	}
	for (i = 0; i < sizeof bads / sizeof bads[0]; i++) {
		const char *t = q(bads[i].spec);
		gb_job *job = gb_job_parse(t, strlen(t), &p);

		GB_CHECK(job == NULL && p.status == 422 && strcmp(p.pointer, bads[i].pointer) == 0,
			 "%s: want 422 at %s, got %d at %s (%s)", bads[i].spec, bads[i].pointer,
			 job ? 0 : p.status, job ? "" : p.pointer, job ? "" : p.detail);
		/* Every problem type has its own title (issue 16: invalid-combination was
		 * answered "Error"). */
		GB_CHECK(job != NULL || strcmp(p.title, "Error") != 0, "%s: type %s titled "
			 "\"Error\"", bads[i].spec, p.type);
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
	test_issue10();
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
