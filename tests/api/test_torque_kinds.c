/*
 * test_torque_kinds.c: model.torque in the stability, ihb and basin jobs (api/stability.c,
 * api/ihb.c, api/basin.c) and its work in every kind, through gb_job_parse and gb_job_run, with the numbers checked:
 *
 *   stability, constant torque m with gamma = 0 (core/stability.h):
 *     - accepted; the canonical text holds the torque; the equilibria's states are
 *       (0, asin m, 0) and (0, pi - asin m, 0) (closed form, 1e-15); the Floquet
 *       multipliers are exp(lambda T) of the eigenvalues (J is constant at gamma = 0;
 *       1e-8 relative of each |mu|); inverted unstable, hanging stable;
 *     - a zero torque gives the equilibria of no torque, number for number;
 *     - refused with the reason: gamma != 0 (no equilibrium), a periodic torque, |m| > 1,
 *       a chart with a torque;
 *   ihb, with gamma = 0.5 (the orbits near the hanging position):
 *     - constant torque 0.1 by method ihb (N = 32) and method shooting: the same section
 *       point to 1e-8 (the integrated orbit against harmonic balance), the same
 *       multipliers to 1e-6 of |mu1|; t_on does not move the orbit (1e-12);
 *     - periodic torque 0.1 sin(eta tau / 2) with q = 2 (omega / eta = 1/2): ihb against
 *       shooting as above; with q = 1: refused (/model/torque/omega);
 *     - square wave: ihb refuses it (/model/torque/type), shooting finds its orbit and
 *       the orbit's last sample returns to the section point (1e-8);
 *     - a torque harmonic above N refused (/harmonics), continuation in eta with a
 *       periodic torque refused (/continuation/parameter);
 *     - continuation in gamma with the constant torque, on the shooting and on the ihb
 *       equations: branch points (first, middle, last) are the torqued orbits shooting
 *       finds at their gamma (1e-8);
 *   the work of a square torque (every switch a stop of the integrator): refused at
 *     /model/torque/frequency above 2e7 switches in simulate (t_end), bifurcation (the
 *     sweep's runs), lyapunov, ihb (transient and one period per orbit) and basin (one
 *     map per cell); 2e7 exactly accepted;
 *   basin, gamma 2.9 with a constant torque 0.0002 on a 15 x 15 scene (x1 = 0):
 *     - the rotating pair, both verified; the job's check integrates every cell again
 *       (check_cells = cells) and agrees on >= 97 %; micm and direct give the fractions
 *       to 0.03; the torque moves them by more than 0.1 against the job without it (the
 *       independent scalar reference is tests/core/test_basin_torque.c's);
 *     - refused: t_on > 0, omega = eta / 2 (the map would not be T-periodic).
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

/* The result document of a spec, or NULL (the problem printed). */
static json_t *run(const char *spec)
{
	gb_problem p;
	gb_job *j = parse_q(spec, &p);
	char *res = NULL;
	size_t len;
	json_t *doc = NULL;

	if (j == NULL || gb_job_run(j, NULL, NULL, &res, &len, &p) != GB_OK)
		fprintf(stderr, "%s: %s\n", spec, p.detail);
	else
		doc = json_loads(res, 0, NULL);
	free(res);
	gb_job_free(j);
	return doc;
}

/* A 422 of type at pointer (and a piece of the detail), or a failed check. */
static void refused(const char *spec, const char *type, const char *pointer, const char *says)
{
	gb_problem p;
	gb_job *j = parse_q(spec, &p);

	GB_CHECK(j == NULL && p.status == 422 && strcmp(p.type, type) == 0 &&
		 strcmp(p.pointer, pointer) == 0 && (says == NULL || strstr(p.detail, says)),
		 "%s: want 422 %s at %s, got %d %s at %s (%s)", spec, type, pointer, p.status,
		 p.type, p.pointer, p.detail);
	if (j == NULL)
		printf("refused as wanted: %s: %s\n", pointer, p.detail);
	gb_job_free(j);
}

static double num(const json_t *v)
{
	return json_number_value(v);
}

/* ---- stability ------------------------------------------------------------------ */

static void check_stability(void)
{
	const double mt = 0.3, T = 2 * M_PI / 0.12;
	gb_problem p;
	gb_job *j = parse_q("{'kind':'stability','model':{'gamma':0,'torque':{'type':"
			    "'constant','value':0.3}}}", &p);
	json_t *doc, *d0, *eqs, *eqs0;
	size_t e, i, k;

	GB_CHECK(j != NULL, "stability with a constant torque accepted (%s)", p.detail);
	GB_CHECK(j && strstr(gb_job_canonical(j), "\"torque\":{\"t_on\":0,\"type\":"
			     "\"constant\",\"value\":0.3}"), "canonical: %s",
		 j ? gb_job_canonical(j) : "");
	gb_job_free(j);
	doc = run("{'kind':'stability','model':{'gamma':0,'torque':{'type':'constant',"
		  "'value':0.3}}}");
	GB_CHECK(doc != NULL, "stability runs");
	if (doc == NULL)
		return;
	GB_CHECK_ABS(num(json_object_get(json_object_get(doc, "torque"), "value")), mt, 0,
		     "the result's torque value");
	eqs = json_object_get(doc, "equilibria");
	for (e = 0; e < 2; e++) {
		const json_t *q = json_array_get(eqs, e), *st = json_object_get(q, "state");
		const json_t *lam = json_object_get(q, "eigenvalues");
		const json_t *mu = json_object_get(q, "floquet_multipliers");
		double want = e == 0 ? asin(mt) : M_PI - asin(mt);

		GB_CHECK_ABS(num(json_array_get(st, 1)), want, 1e-15, "equilibrium %zu beta", e);
		GB_CHECK(num(json_array_get(st, 0)) == 0 && num(json_array_get(st, 2)) == 0,
			 "x1 = x3 = 0");
		GB_CHECK(strcmp(json_string_value(json_object_get(q, "verdict")),
				e == 0 ? "unstable" : "stable") == 0, "verdict %zu", e);
		for (i = 0; i < 3; i++) {
			double re = num(json_array_get(json_array_get(lam, i), 0));
			double im = num(json_array_get(json_array_get(lam, i), 1));
			double r = exp(re * T), best = INFINITY;

			for (k = 0; k < 3; k++) {
				const json_t *m = json_array_get(mu, k);

				best = fmin(best, hypot(num(json_array_get(m, 0)) - r * cos(im * T),
							num(json_array_get(m, 1)) - r * sin(im * T)));
			}
			GB_CHECK(best <= 1e-8 * r, "eq %zu: mu = exp(lambda T) for lambda %zu "
				 "(%.3g of %.3g)", e, i, best, r);
		}
	}
	d0 = run("{'kind':'stability','model':{'gamma':0}}");
	json_decref(doc);
	doc = run("{'kind':'stability','model':{'gamma':0,'torque':{'type':'constant',"
		  "'value':0}}}");
	eqs = doc ? json_object_get(doc, "equilibria") : NULL;
	eqs0 = d0 ? json_object_get(d0, "equilibria") : NULL;
	GB_CHECK(eqs && eqs0 && json_equal(eqs, eqs0), "a zero torque: the equilibria of none");
	json_decref(doc);
	json_decref(d0);
	refused("{'kind':'stability','model':{'gamma':0.5,'torque':{'type':'constant',"
		"'value':0.1}}}", "invalid-combination", "/model/torque", "no equilibrium");
	refused("{'kind':'stability','model':{'gamma':0,'torque':{'type':'periodic',"
		"'amplitude':0.1}}}", "invalid-combination", "/model/torque", "ihb");
	refused("{'kind':'stability','model':{'gamma':0,'torque':{'type':'constant',"
		"'value':1.5}}}", "out-of-range", "/model/torque/value", "exceeds");
	refused("{'kind':'stability','model':{'gamma':0,'torque':{'type':'constant',"
		"'value':0.1}},'chart':{'gamma':{'from':0,'to':1,'count':3},'eta':{'from':0.5,"
		"'to':1,'count':2}}}", "invalid-combination", "/chart", NULL);
}

/* ---- ihb ------------------------------------------------------------------------ */

#define IHB(extra, torque) "{'kind':'ihb','model':{'gamma':0.5,'torque':" torque "}," \
	"'initial':[0,2.9,0],'transient_periods':80,'max_points':9" extra "}"
#define CONST01 "{'type':'constant','value':0.1}"
#define PER "{'type':'periodic','amplitude':0.1,'omega':0.06}"
#define SQUARE "{'type':'square','amplitude':0.1,'frequency':0.038197186342054881}"

/* The largest |a - b| over two arrays of states (beta modulo 2 pi). */
static double states_dist(const json_t *a, const json_t *b)
{
	double d = 0;
	size_t i, k;

	if (json_array_size(a) != json_array_size(b) || json_array_size(a) == 0)
		return INFINITY;
	for (i = 0; i < json_array_size(a); i++)
		for (k = 0; k < 3; k++) {
			double x = num(json_array_get(json_array_get(a, i), k)) -
				   num(json_array_get(json_array_get(b, i), k));

			d = fmax(d, fabs(k == 1 ? remainder(x, 2 * M_PI) : x));
		}
	return d;
}

/* The distance of two multiplier sets over the best pairing. */
static double mult_dist(const json_t *a, const json_t *b)
{
	static const int P[6][3] = { { 0, 1, 2 }, { 0, 2, 1 }, { 1, 0, 2 }, { 1, 2, 0 },
				     { 2, 0, 1 }, { 2, 1, 0 } };
	double best = INFINITY;
	int p, k;

	for (p = 0; p < 6; p++) {
		double d = 0;

		for (k = 0; k < 3; k++) {
			const json_t *x = json_array_get(a, (size_t)k), *y = json_array_get(b,
								(size_t)P[p][k]);

			d = fmax(d, hypot(num(json_array_get(x, 0)) - num(json_array_get(y, 0)),
					  num(json_array_get(x, 1)) - num(json_array_get(y, 1))));
		}
		best = fmin(best, d);
	}
	return best;
}

static void ihb_vs_shooting(const char *what, const char *s_ihb, const char *s_sh)
{
	json_t *a = run(s_ihb), *b = run(s_sh);
	double d, dm, mu1 = 0;

	GB_CHECK(a && b, "%s: both run", what);
	if (a && b) {
		const json_t *m = json_object_get(b, "floquet_multipliers");

		mu1 = hypot(num(json_array_get(json_array_get(m, 0), 0)),
			    num(json_array_get(json_array_get(m, 0), 1)));
		d = states_dist(json_object_get(a, "section"), json_object_get(b, "section"));
		dm = mult_dist(json_object_get(a, "floquet_multipliers"), m);
		printf("%s: |ihb - shooting| %.2e, multipliers %.2e (|mu1| %.3g)\n", what, d, dm,
		       mu1);
		GB_CHECK(d <= 1e-8, "%s: ihb's section is shooting's to 1e-8 (%.3g)", what, d);
		GB_CHECK(dm <= 1e-6 * mu1, "%s: multipliers to 1e-6 |mu1| (%.3g)", what, dm);
	}
	json_decref(a);
	json_decref(b);
}

/*
 * Continuation in gamma of the torqued orbit (constant 0.1, from gamma 0.5 over
 * [0.4, 0.6]) on the shooting or the ihb equations: the first, middle and last points of
 * the branch are each the orbit shooting finds at that gamma with the torque, from that
 * point (1e-8 on the section; without the torque beta would sit near pi, 0.1 away).
 */
static void check_continuation(const char *what, const char *on)
{
	char spec[1024];
	json_t *d;
	const json_t *br, *par, *sec;
	size_t n, k;

	snprintf(spec, sizeof spec, IHB(",'harmonics':32,'continuation':{'from':0.4,'to':0.6,"
					"'max_points':10%s}", CONST01), on);
	d = run(spec);
	br = d ? json_object_get(d, "branch") : NULL;
	par = json_object_get(br, "parameter");
	sec = json_object_get(br, "section");
	n = json_array_size(par);
	GB_CHECK(n >= 3 && json_array_size(sec) == n, "%s: a branch (%zu points)", what, n);
	for (k = 0; n >= 3 && k < 3; k++) {
		size_t i = k == 0 ? 0 : k == 1 ? n / 2 : n - 1;
		const json_t *x = json_array_get(json_array_get(sec, i), 0);
		json_t *r, *want;
		char s2[1024];

		snprintf(s2, sizeof s2, "{'kind':'ihb','method':'shooting','model':{'gamma':%.17g,"
			 "'torque':" CONST01 "},'initial':[%.17g,%.17g,%.17g],'transient_periods':"
			 "0,'max_points':3}", num(json_array_get(par, i)),
			 num(json_array_get(x, 0)), num(json_array_get(x, 1)),
			 num(json_array_get(x, 2)));
		r = run(s2);
		want = json_array();
		json_array_append(want, (json_t *)x);
		GB_CHECK(r && states_dist(json_object_get(r, "section"), want) <= 1e-8,
			 "%s: branch point %zu (gamma %.6g) is shooting's torqued orbit (%.3g)",
			 what, i, num(json_array_get(par, i)),
			 r ? states_dist(json_object_get(r, "section"), want) : INFINITY);
		json_decref(want);
		json_decref(r);
	}
	json_decref(d);
}

static void check_ihb(void)
{
	json_t *a, *b;

	ihb_vs_shooting("constant", IHB(",'harmonics':32", CONST01),
			IHB(",'method':'shooting'", CONST01));
	ihb_vs_shooting("periodic eta / 2, q 2", IHB(",'harmonics':32,'q':2", PER),
			IHB(",'method':'shooting','q':2", PER));
	a = run(IHB(",'harmonics':32", CONST01));
	b = run(IHB(",'harmonics':32", "{'type':'constant','value':0.1,'t_on':5}"));
	GB_CHECK(a && b && states_dist(json_object_get(a, "section"),
				       json_object_get(b, "section")) <= 1e-12,
		 "t_on does not move the periodic orbit");
	json_decref(a);
	json_decref(b);
	a = run(IHB(",'method':'shooting'", SQUARE));
	GB_CHECK(a != NULL, "square wave by shooting");
	if (a != NULL) {
		const json_t *x = json_object_get(json_object_get(a, "orbit"), "x");
		json_t *first = json_array(), *last = json_array();

		json_array_append(first, json_array_get(json_object_get(a, "section"), 0));
		json_array_append(last, json_array_get(x, json_array_size(x) - 1));
		GB_CHECK(states_dist(first, last) <= 1e-8, "square: the orbit closes (%.3g)",
			 states_dist(first, last));
		json_decref(first);
		json_decref(last);
	}
	json_decref(a);
	refused(IHB(",'harmonics':32", SQUARE), "invalid-combination", "/model/torque/type",
		"harmonics without end");
	refused(IHB(",'harmonics':32", PER), "invalid-combination", "/model/torque/omega",
		"does not divide");
	refused(IHB(",'harmonics':32", "{'type':'periodic','amplitude':0.1,"
		    "'omega':0.16970562748477142}"), "invalid-combination", "/model/torque/omega",
		NULL);
	refused(IHB(",'harmonics':3", "{'type':'periodic','amplitude':0.1,'omega':0.6}"),
		"out-of-range", "/harmonics", "harmonic 5");
	refused(IHB(",'harmonics':32,'q':2,'continuation':{'parameter':'eta','from':0.1,"
		    "'to':0.14}", PER), "invalid-combination", "/continuation/parameter", "eta");
	check_continuation("shooting", "");
	check_continuation("ihb", ",'on':'ihb'");
}

/* ---- basin ---------------------------------------------------------------------- */

#define BASIN(method, torque) "{'kind':'basin','model':{'gamma':2.9" torque "},'grid':" \
	"{'x1':0,'beta':{'from':-3.141592653589793,'to':3.141592653589793,'count':15}," \
	"'beta_dot':{'from':-3,'to':3,'count':15}},'method':'" method "','check_cells':225}"
#define TQ ",'torque':{'type':'constant','value':0.0002}"

/* The attractors' (winding, fraction) of a basin result, by winding -1 then +1. */
static void basin_fractions(const json_t *doc, double frac[2], int *verified)
{
	const json_t *at = json_object_get(doc, "attractors");
	size_t i;

	frac[0] = frac[1] = 0;
	*verified = 1;
	for (i = 0; i < json_array_size(at); i++) {
		const json_t *a = json_array_get(at, i);
		double w = num(json_object_get(a, "winding"));

		if (w == -1 || w == 1)
			frac[w > 0] = num(json_object_get(a, "fraction"));
		if (!json_is_true(json_object_get(a, "verified")))
			*verified = 0;
	}
}

static void check_basin(void)
{
	json_t *a = run(BASIN("direct", TQ)), *b = run(BASIN("micm", TQ)), *c = run(BASIN("direct", ""));
	double fa[2], fb[2], fc[2];
	int va, vb, vc;

	GB_CHECK(a && b && c, "basin jobs run");
	if (a && b && c) {
		const json_t *chk = json_object_get(json_object_get(a, "accuracy"), "check");

		basin_fractions(a, fa, &va);
		basin_fractions(b, fb, &vb);
		basin_fractions(c, fc, &vc);
		printf("basin with torque 0.0002: R- %.3f R+ %.3f (micm %.3f %.3f; no torque "
		       "%.3f %.3f); check %g\n", fa[0], fa[1], fb[0], fb[1], fc[0], fc[1],
		       num(json_object_get(chk, "agreement")));
		GB_CHECK(json_array_size(json_object_get(a, "attractors")) == 2 && va && vb,
			 "the rotating pair, verified, with the torque");
		GB_CHECK(num(json_object_get(chk, "agreement")) >= 0.97, "every cell integrated "
			 "again agrees (%g)", num(json_object_get(chk, "agreement")));
		GB_CHECK(fabs(fa[0] - fb[0]) <= 0.03 && fabs(fa[1] - fb[1]) <= 0.03,
			 "micm = direct fractions to 0.03");
		GB_CHECK(fabs(fa[0] - fc[0]) > 0.1, "the torque moves the basins (%.3f against "
			 "%.3f)", fa[0], fc[0]);
	}
	json_decref(a);
	json_decref(b);
	json_decref(c);
	refused("{'kind':'basin','model':{'torque':{'type':'constant','value':0.01,'t_on':3}}}",
		"invalid-combination", "/model/torque/t_on", NULL);
	refused("{'kind':'basin','model':{'torque':{'type':'periodic','amplitude':0.01,"
		"'omega':0.06}}}", "invalid-combination", "/model/torque/omega", NULL);
}

/* ---- the work of a square torque ------------------------------------------------ */

#define SQ(f) "'torque':{'type':'square','amplitude':0.01,'frequency':" f "}"
#define F_T "190.98593171027440"   /* 1e4 cycles per T */

static void check_work(void)
{
	gb_problem p;
	gb_job *j;

	refused("{'kind':'simulate','model':{" SQ("10000") "},'initial':[0,0.1,0],'t_end':1e7}",
		"out-of-range", "/model/torque/frequency", "switches 2e+11 times over t_end");
	refused("{'kind':'bifurcation','model':{" SQ(F_T) "},'from':2.5,'to':3,'count':11}",
		"out-of-range", "/model/torque/frequency", "the sweep's runs");
	refused("{'kind':'lyapunov','model':{" SQ("10000") "}}", "out-of-range",
		"/model/torque/frequency", "switches");
	refused("{'kind':'ihb','model':{" SQ(F_T) "},'method':'shooting','transient_periods':"
		"10000}", "out-of-range", "/model/torque/frequency", "one period of each orbit");
	refused("{'kind':'basin','model':{" SQ(F_T) "},'grid':{'x1':{'from':-1,'to':1,"
		"'count':11},'beta':{'from':-1,'to':1,'count':11},'beta_dot':{'from':-1,'to':1,"
		"'count':11}}}", "out-of-range", "/model/torque/frequency", "each cell");
	/* at the cap (2e7 switches: frequency 1 over 1e7 tau) accepted */
	j = parse_q("{'kind':'simulate','model':{" SQ("1") "},'initial':[0,0.1,0],'t_end':1e7}",
		    &p);
	GB_CHECK(j != NULL, "2e7 switches accepted: %s", j ? "" : p.detail);
	gb_job_free(j);
}

int main(void)
{
	check_work();
	check_stability();
	check_ihb();
	check_basin();
	return gb_test_done();
}
