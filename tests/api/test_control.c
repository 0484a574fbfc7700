/*
 * test_control.c: the control kind through the api (issue 13).
 *
 * Chaotic operating points (tests/figures/REPORT.md, the session's contract): gamma
 * 3.077 from P (R+, largest exponent +0.009), gamma 2.822 from O (set O, +0.024).
 *
 *   - bad specs, each with its status and the JSON pointer of the field to change
 *     (strategy type and parameters, refusals: a delay longer than the run or reaching
 *     before tau = 0, a dither whose stops exceed the cap, a target for another
 *     strategy, a scan parameter the strategy lacks or out of its bounds, the work cap);
 *   - canonical text: defaults written (omega = eta), another type's rows never
 *     written, section_points clipped;
 *   - delayed feedback at 3.077, K 0.05, tau_d = T: the judgement says controlled; the
 *     target is the R+ 1T orbit, left by a period doubling (one real multiplier < -1,
 *     none > 1: not odd-number limited); the orbit reached equals an independent ihb
 *     job (method shooting) to 1e-8, the effort over the last 100 periods is below 1e-6
 *     of its start, the controlled delay system's exponent is negative;
 *   - the same with tau_d = 1.001 T: a residual effort (above 1e-4, and 1e5 times the
 *     exact delay's) and the orbit reached is not the target (distance > 1e-3);
 *   - the odd-number limitation: the target (0, pi, 0) at 2.822 (one real multiplier >
 *     1) is reported infeasible; in scan mode the rows are skipped (null exponents);
 *   - a constant-torque scan at 2.822 (5 values, 0 .. 0.2): positive exponent without
 *     torque, negative from 0.05 on; the text (less cost) the same from gb_job_run and
 *     from the tasks run on two threads in reverse order; the same scan on the scalar
 *     path (hmax 1000, never reached): exponents within 3 combined errors + 1e-3 of the
 *     batched rows', the effort to 1e-7, accuracy.batched on the batched path only;
 *   - adaptive (the sampled law on gamma toward beta_dot(nT) = 0.2557, the R+ 1T
 *     orbit's at gamma 3): mu* = 3 to 1e-5, and the orbit reached equals the ihb job's at
 *     gamma 3 (shooting) to 1e-6;
 *   - the continuous adaptive law (core's test_adaptive_continuous run: beta's period mean
 *     toward the 1T orbit's at 3.041): judged controlled, mu* = 3.041 to 1e-8 (measured
 *     1e-10), the uncontrolled system at mu* within 1e-8 of the point reached (9.6e-11);
 *     with output alpha_dot (whose period mean is 0 on every periodic orbit) the
 *     judgement's note mean_output, absent for beta;
 *   - bang-bang at 3.069 (the core's settings: e on alpha_dot, u on the alpha axis, K
 *     0.01, delta 1e-3): the switching fraction decays below a third of the first
 *     period's, |e| within delta (1e-5 relative), the exponent reported with its error;
 *     the judgement is left to the run (the motion need not settle);
 *   - bang-bang by the paper's law (law rates) at 2.91 and 3.069: runs, |e| within
 *     delta, the controlled exponent null with its reason (check_bang_rates);
 *   - model.torque (constant 0.05 from 20 T) with strategy constant_torque 0 equals
 *     strategy constant_torque 0.05 (section points and exponent to 1e-12; measured
 *     equal), the effort being the strategy's alone (0 against 0.05);
 *   - dither at 2.822 (amplitude 0.5): the section points approach the averaged
 *     system's orbit (cos(A) sin beta) as the frequency grows, about as 1 / frequency.
 */
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "api/api.h"
#include "tests/test.h"

#define P_MODEL "'model':{'gamma':3.077},'initial':[0.085788274472,0.295258439767,0.221746301068]"
#define O_MODEL "'model':{'gamma':2.822},'initial':[0.12065719425,0.371906306461,0.284287959965]"
#define T_PERIOD 52.35987755982988

static const char *q(const char *s)
{
	static char buf[4096];
	size_t i;

	for (i = 0; s[i] != '\0' && i + 1 < sizeof buf; i++)
		buf[i] = s[i] == '\'' ? '"' : s[i];
	buf[i] = '\0';
	return buf;
}

static gb_job *parse(const char *s, gb_problem *p)
{
	const char *t = q(s);

	return gb_job_parse(t, strlen(t), p);
}

/* The result of spec as a tree (NULL on failure, reported). */
static json_t *run(const char *spec)
{
	gb_problem p;
	gb_job *j = parse(spec, &p);
	char *text = NULL;
	size_t len = 0;
	json_t *doc = NULL;

	GB_CHECK(j != NULL, "parse %s: %s", spec, j ? "" : p.detail);
	if (j == NULL)
		return NULL;
	if (gb_job_run(j, NULL, NULL, &text, &len, &p) == GB_OK)
		doc = json_loadb(text, len, 0, NULL);
	else
		GB_CHECK(0, "run %s: %s", spec, p.detail);
	free(text);
	gb_job_free(j);
	return doc;
}

static double num(const json_t *doc, const char *path)
{
	const json_t *v = doc;
	char buf[256], *tok, *save = NULL;

	snprintf(buf, sizeof buf, "%s", path);
	for (tok = strtok_r(buf, "/", &save); tok && v; tok = strtok_r(NULL, "/", &save))
		v = json_is_array(v) ? json_array_get(v, (size_t)strtol(tok, NULL, 10))
				     : json_object_get(v, tok);
	return json_is_number(v) ? json_number_value(v) : NAN;
}

static const json_t *at(const json_t *doc, const char *a, const char *b)
{
	const json_t *v = json_object_get(doc, a);

	return b ? json_object_get(v, b) : v;
}

/* max-norm with beta modulo 2 pi */
static double dist(const json_t *x, const json_t *y)
{
	double d = 0;
	int k;

	for (k = 0; k < 3; k++) {
		double e = json_number_value(json_array_get(x, k)) -
			   json_number_value(json_array_get(y, k));

		d = fmax(d, fabs(k == 1 ? remainder(e, 2 * M_PI) : e));
	}
	return d;
}

/* ---- specs refused ---------------------------------------------------------------- */

typedef struct bad {
	const char *spec;
	const char *pointer;
} bad;

#define C "'kind':'control',"
static const bad bads[] = {
	{"{'kind':'control'}", "/strategy"},
	{"{" C "'strategy':[]}", "/strategy"},
	{"{" C "'strategy':{}}", "/strategy/type"},
	{"{" C "'strategy':{'type':7}}", "/strategy/type"},
	{"{" C "'strategy':{'type':'ogy'}}", "/strategy/type"},
	{"{" C "'strategy':{'type':'constant_torque','gain':1}}", "/strategy/gain"},
	{"{" C "'strategy':{'type':'constant_torque','value':1000}}", "/strategy/value"},
	{"{" C "'strategy':{'type':'periodic_torque','omega':0}}", "/strategy/omega"},
	{"{" C "'strategy':{'type':'dither','frequency':-1}}", "/strategy/frequency"},
	{"{" C "'strategy':{'type':'dither','where':'inside'}}", "/strategy/where"},
	{"{" C "'strategy':{'type':'dither','frequency':2000}}", "/strategy/frequency"},
	{"{" C "'strategy':{'type':'delayed_feedback','memory':0.95}}", "/strategy/memory"},
	{"{" C "'strategy':{'type':'bang_bang','output':'beta'}}", "/strategy/output"},
	{"{" C "'strategy':{'type':'delayed_feedback','output':'alpha'}}", "/strategy/output"},
	{"{" C "'strategy':{'type':'delayed_feedback','delay_periods':0}}",
	 "/strategy/delay_periods"},
	{"{" C "'strategy':{'type':'delayed_feedback','delay_periods':400}}",
	 "/strategy/delay_periods"},
	{"{" C "'strategy':{'type':'delayed_feedback','t_on_periods':0}}",
	 "/strategy/t_on_periods"},
	{"{" C "'strategy':{'type':'delayed_feedback'},'target':{'q':0}}", "/target/q"},
	{"{" C "'strategy':{'type':'delayed_feedback'},'target':{'guess':[1,2]}}",
	 "/target/guess"},
	{"{" C "'strategy':{'type':'delayed_feedback'},'target':{'from_job':'abc'}}",
	 "/target/from_job"},
	{"{" C "'strategy':{'type':'delayed_feedback'},'target':{'from_job':"
	 "'0000000000000000000000000000000000000000000000000000000000000000'}}",
	 "/target/from_job"},
	{"{" C "'strategy':{'type':'adaptive','parameter':'eta'}}", "/strategy/parameter"},
	{"{" C "'strategy':{'type':'adaptive','G':'cube'}}", "/strategy/G"},
	{"{" C "'strategy':{'type':'bang_bang','threshold':0}}", "/strategy/threshold"},
	{"{" C "'strategy':{'type':'bang_bang','release':1}}", "/strategy/release"},
	{"{" C "'strategy':{'type':'bang_bang','law':'paper'}}", "/strategy/law"},
	{"{" C "'strategy':{'type':'bang_bang','law':'rates','output':'alpha_dot','channel':"
	 "'x3'}}", "/strategy/channel"},
	{"{" C "'strategy':{'type':'bang_bang','law':'rates','output':'beta_dot','channel':"
	 "'alpha'}}", "/strategy/channel"},
	{"{" C "'strategy':{'type':'constant_torque'},'target':{}}", "/target"},
	{"{" C "'strategy':{'type':'constant_torque'},'scan':{'parameter':'gain','from':0,"
	 "'to':1}}", "/scan/parameter"},
	{"{" C "'strategy':{'type':'constant_torque'},'scan':{'parameter':'value','from':0,"
	 "'to':1000}}", "/scan/to"},
	{"{" C "'strategy':{'type':'constant_torque'},'scan':{'parameter':'value','from':1,"
	 "'to':0}}", "/scan/to"},
	{"{" C "'strategy':{'type':'constant_torque'},'scan':{'parameter':'value','from':0}}",
	 "/scan/to"},
	{"{" C "'strategy':{'type':'constant_torque'},'periods':20000,'scan':{'parameter':"
	 "'value','from':0,'to':1,'count':401}}", "/scan/count"},
	{"{" C "'strategy':{'type':'delayed_feedback'},'scan':{'parameter':'delay_periods',"
	 "'from':0.5,'to':500}}", "/scan/to"},
	{"{" C "'strategy':{'type':'constant_torque'},'periods':100,'transient_periods':100}",
	 "/transient_periods"},
	{"{" C "'strategy':{'type':'constant_torque'},'integrator':{'method':'rk4'}}",
	 "/integrator/method"},
	{"{" C "'strategy':{'type':'constant_torque'},'model':{'J11':-1}}", "/model/J11"},
	{"{" C "'strategy':{'type':'constant_torque'},'initial':[0,0,1e9]}", "/initial/2"},
	{"{" C "'strategy':{'type':'constant_torque'},'extra':1}", "/extra"},
	{"{" C "'model':{'torque':{'type':'square','amplitude':0.1,'frequency':1000}},"
	 "'strategy':{'type':'constant_torque'}}", "/model/torque/frequency"},
	{"{" C "'model':{'torque':{'type':'square','amplitude':0.1,'frequency':0.01}},"
	 "'strategy':{'type':'adaptive'}}", "/model/torque/frequency"},
};

static void check_bad(void)
{
	size_t i;

	for (i = 0; i < sizeof bads / sizeof bads[0]; i++) {
		gb_problem p;
		gb_job *j = parse(bads[i].spec, &p);

		GB_CHECK(j == NULL && p.status == 422 && strcmp(p.pointer, bads[i].pointer) == 0,
			 "bad spec %s: want 422 at %s, got %d at %s (%s)", bads[i].spec,
			 bads[i].pointer, j ? 0 : p.status, j ? "" : p.pointer, j ? "" : p.detail);
		gb_job_free(j);
	}
	/* the refusals say what to change */
	{
		gb_problem p;
		gb_job *j = parse("{" C "'strategy':{'type':'dither','frequency':2000}}", &p);

		GB_CHECK(j == NULL && strstr(p.detail, "give a frequency <=") != NULL,
			 "dither refusal: %s", p.detail);
		gb_job_free(j);
		j = parse("{" C "'strategy':{'type':'delayed_feedback','delay_periods':400}}", &p);
		GB_CHECK(j == NULL && strstr(p.detail, "give periods >= 400") != NULL,
			 "delay refusal: %s", p.detail);
		gb_job_free(j);
	}
}

static void check_canonical(void)
{
	gb_problem p;
	gb_job *a = parse("{" C "'strategy':{'type':'periodic_torque'}}", &p);
	gb_job *b = parse("{" C "'strategy':{'type':'periodic_torque','omega':0.12,'phase':0,"
			  "'amplitude':0.05,'t_on_periods':100},'output':{'section_points':"
			  "100}}", &p);
	gb_job *c = parse("{" C "'strategy':{'type':'bang_bang'}}", &p);
	gb_job *d = parse("{" C "'strategy':{'type':'bang_bang'},'exponent':false}", &p);
	gb_job *g = parse("{" C "'strategy':{'type':'bang_bang','law':'relay'}}", &p);
	gb_job *h = parse("{" C "'strategy':{'type':'bang_bang','law':'rates'}}", &p);
	gb_job *e = parse("{" C "'strategy':{'type':'constant_torque'},'periods':50,"
			  "'transient_periods':40,'output':{'section_points':1000}}", &p);
	gb_job *f = parse("{" C "'strategy':{'type':'constant_torque'},'periods':50,"
			  "'transient_periods':40,'output':{'section_points':10}}", &p);

	GB_CHECK(a && b && strcmp(gb_job_canonical(a), gb_job_canonical(b)) == 0,
		 "defaults written: %s", a ? gb_job_canonical(a) : "");
	GB_CHECK(a && strstr(gb_job_canonical(a), "\"omega\":0.12") != NULL &&
		 strstr(gb_job_canonical(a), "gain") == NULL &&
		 strstr(gb_job_canonical(a), "\"type\":\"periodic_torque\"") != NULL,
		 "the type's rows only: %s", a ? gb_job_canonical(a) : "");
	GB_CHECK(c && d && strcmp(gb_job_canonical(c), gb_job_canonical(d)) != 0,
		 "bang_bang: the exponent (of the uncontrolled run) is part of the job");
	GB_CHECK(c && g && strcmp(gb_job_canonical(c), gb_job_canonical(g)) == 0 &&
		 strstr(gb_job_canonical(c), "law") == NULL,
		 "law relay, the default, is not written (the ids of earlier jobs stay): %s",
		 c ? gb_job_canonical(c) : "");
	GB_CHECK(h && strstr(gb_job_canonical(h), "\"law\":\"rates\"") != NULL,
		 "law rates written: %s", h ? gb_job_canonical(h) : "");
	GB_CHECK(e && f && strcmp(gb_job_canonical(e), gb_job_canonical(f)) == 0,
		 "section_points clipped to the window");
	GB_CHECK(a && strstr(gb_job_canonical(a), "\"target\"") == NULL, "no target written");
	gb_job_free(a);
	gb_job_free(b);
	gb_job_free(c);
	gb_job_free(d);
	gb_job_free(e);
	gb_job_free(f);
	gb_job_free(g);
	gb_job_free(h);
}

/* ---- delayed feedback ------------------------------------------------------------- */

static double check_delayed(void)
{
	json_t *r = run("{'kind':'control'," P_MODEL ",'strategy':{'type':'delayed_feedback',"
			"'gain':0.05},'periods':200,'transient_periods':100}");
	json_t *ref = run("{'kind':'ihb','method':'shooting','q':1,'model':{'gamma':3.077},"
			  "'initial':[0.085788274472,0.295258439767,0.221746301068],"
			  "'transient_periods':0,'max_points':8}");
	const json_t *sec, *tg;
	double rms = NAN, mu0, mu1;
	size_t n;

	if (r == NULL || ref == NULL)
		goto out;
	GB_CHECK(json_is_true(at(r, "judgement", "controlled")), "delayed feedback: %s",
		 json_string_value(at(r, "judgement", "reason")));
	tg = json_object_get(r, "target");
	GB_CHECK(json_is_true(json_object_get(tg, "found")) &&
		 json_is_false(json_object_get(tg, "odd_number_limited")) &&
		 num(tg, "real_above_one") == 0, "target: found, not odd-number limited");
	mu0 = num(tg, "multipliers/0/0");
	mu1 = num(tg, "multipliers/0/1");
	GB_CHECK(mu0 < -1 && mu1 == 0, "left by a period doubling: multiplier %g%+gi", mu0, mu1);
	GB_CHECK(dist(json_array_get(json_object_get(tg, "section"), 0),
		      json_array_get(json_object_get(ref, "section"), 0)) <= 1e-8,
		 "the target is the ihb job's orbit to 1e-8");
	sec = at(at(r, "controlled", "section"), "x", NULL);
	n = json_array_size(sec);
	GB_CHECK(n == 100 && dist(json_array_get(sec, n - 1),
				  json_array_get(json_object_get(ref, "section"), 0)) <= 1e-8,
		 "the orbit reached is the ihb job's to 1e-8 (%zu points)", n);
	rms = num(r, "effort/rms_last");
	GB_CHECK(rms <= 1e-6 * num(r, "effort/early_rms"), "effort falls: %g against %g", rms,
		 num(r, "effort/early_rms"));
	GB_CHECK(num(r, "controlled/exponent") + 2 * num(r, "controlled/exponent_error") < 0 &&
		 num(r, "uncontrolled/exponent") - 2 * num(r, "uncontrolled/exponent_error") > 0,
		 "exponents: uncontrolled %g > 0, controlled delay system %g < 0",
		 num(r, "uncontrolled/exponent"), num(r, "controlled/exponent"));
out:
	json_decref(r);
	json_decref(ref);
	return rms;
}

static void check_delay_off(double rms_exact)
{
	json_t *r = run("{'kind':'control'," P_MODEL ",'strategy':{'type':'delayed_feedback',"
			"'gain':0.05,'delay_periods':1.001},'periods':200,'transient_periods':100,"
			"'exponent':false}");
	double rms = num(r, "effort/rms_last");

	GB_CHECK(rms > 1e-4 && rms > 1e5 * rms_exact, "a delay off by 1e-3 leaves a residual "
		 "effort: %g (exact delay %g)", rms, rms_exact);
	GB_CHECK(num(r, "target/distance") > 1e-3, "... and misses the target: %g",
		 num(r, "target/distance"));
	GB_CHECK(json_is_false(at(r, "judgement", "controlled")), "not judged controlled");
	json_decref(r);
}

static void check_odd_number(void)
{
	json_t *r = run("{'kind':'control'," O_MODEL ",'strategy':{'type':'delayed_feedback',"
			"'gain':0.05},'periods':20,'transient_periods':10,'exponent':false,"
			"'target':{'guess':[0,3.141592653589793,0]}}");
	json_t *s = run("{'kind':'control'," O_MODEL ",'strategy':{'type':'delayed_feedback'},"
			"'periods':200,'transient_periods':100,'target':{'guess':[0,"
			"3.141592653589793,0]},'scan':{'parameter':'gain','from':0,'to':1,"
			"'count':11}}");

	GB_CHECK(r && json_is_true(at(r, "target", "odd_number_limited")) &&
		 num(r, "target/real_above_one") == 1 &&
		 json_is_true(at(r, "judgement", "infeasible")) &&
		 json_is_false(at(r, "judgement", "controlled")) &&
		 strstr(json_string_value(at(r, "judgement", "reason")), "odd-number") != NULL,
		 "odd-number limited target reported infeasible");
	GB_CHECK(s && json_is_true(at(s, "scan", "skipped")) &&
		 json_is_null(json_array_get(at(s, "scan", "exponent"), 5)) &&
		 json_is_true(at(s, "judgement", "infeasible")),
		 "an infeasible scan is not run");
	/* the rows did not integrate: the uncontrolled run (with its exponent) and 12
	 * shootings only */
	GB_CHECK(s && num(s, "cost/rhs_evals") < 2e7, "skipped rows cost little: %g",
		 num(s, "cost/rhs_evals"));
	json_decref(r);
	json_decref(s);
}

/* ---- scan: the same across threads -------------------------------------------------- */

typedef struct worker {
	gb_job *job;
	gb_task_result **res;
	size_t n, first, step;   /* tasks first, first + step, ... in reverse */
	gb_status rc;
} worker;

static void *work(void *arg)
{
	worker *w = arg;
	size_t k;
	gb_problem p;

	w->rc = GB_OK;
	for (k = w->n; k-- > 0;)
		if (k % w->step == w->first && w->rc == GB_OK)
			w->rc = gb_job_run_task(w->job, k, NULL, NULL, &w->res[k], &p);
	return NULL;
}

/* The text without its cost (wall times differ). */
static char *sans_cost(const char *text, size_t len)
{
	json_t *d = json_loadb(text, len, 0, NULL);
	char *s;

	json_object_del(d, "cost");
	s = json_dumps(d, JSON_COMPACT | JSON_SORT_KEYS | JSON_REAL_PRECISION(17));
	json_decref(d);
	return s;
}

static void check_scan(void)
{
	const char *spec = "{'kind':'control'," O_MODEL ",'strategy':{'type':'constant_torque',"
			   "'t_on_periods':50},'periods':100,'transient_periods':40,'scan':"
			   "{'parameter':'value','from':0,'to':0.2,'count':5}}";
	gb_problem p;
	gb_job *j = parse(spec, &p);
	char *a = NULL, *b = NULL, *sa = NULL, *sb = NULL;
	size_t la = 0, lb = 0, n, k;
	gb_task_result **res;
	worker w[2];
	pthread_t th[2];
	json_t *doc;

	if (j == NULL) {
		GB_CHECK(0, "scan parse: %s", p.detail);
		return;
	}
	n = gb_job_ntasks(j);
	GB_CHECK(n == 2, "scan: 1 + 1 task (the 5 rows batched), not %zu", n);
	GB_CHECK(gb_job_run(j, NULL, NULL, &a, &la, &p) == GB_OK, "scan run: %s", p.detail);
	res = calloc(n, sizeof *res);
	for (k = 0; k < 2; k++) {
		w[k] = (worker){ j, res, n, k, 2, GB_OK };
		pthread_create(&th[k], NULL, work, &w[k]);
	}
	for (k = 0; k < 2; k++)
		pthread_join(th[k], NULL);
	GB_CHECK(w[0].rc == GB_OK && w[1].rc == GB_OK, "tasks on two threads");
	if (w[0].rc == GB_OK && w[1].rc == GB_OK)
		GB_CHECK(gb_job_reduce(j, res, &b, &lb, &p) == GB_OK, "reduce: %s", p.detail);
	if (a != NULL && b != NULL) {
		sa = sans_cost(a, la);
		sb = sans_cost(b, lb);
		GB_CHECK(sa && sb && strcmp(sa, sb) == 0, "scan: the same on one and two threads");
	}
	doc = a ? json_loads(a, 0, NULL) : NULL;
	if (doc != NULL) {
		const json_t *e = at(doc, "scan", "exponent"), *ee = at(doc, "scan", "exponent_error");

		GB_CHECK(num(doc, "uncontrolled/exponent") > 0.01, "chaos without torque: %g",
			 num(doc, "uncontrolled/exponent"));
		GB_CHECK(json_number_value(json_array_get(e, 0)) -
			 2 * json_number_value(json_array_get(ee, 0)) > 0,
			 "torque 0: positive exponent %g", json_number_value(json_array_get(e, 0)));
		for (k = 1; k < 5; k++)
			GB_CHECK(json_number_value(json_array_get(e, k)) +
				 2 * json_number_value(json_array_get(ee, k)) < 0,
				 "torque %g: negative exponent %g", 0.05 * (double)k,
				 json_number_value(json_array_get(e, k)));
	}
	json_decref(doc);
	for (k = 0; k < n; k++)
		gb_task_result_free(res[k]);
	free(res);
	free(a);
	free(b);
	free(sa);
	free(sb);
	gb_job_free(j);
}

/*
 * The same scan on the scalar path (an hmax of 1000 tau, which no step reaches, takes
 * the batch away): no accuracy.batched, one task a value, and each value's exponent
 * within 3 combined errors + 1e-3 of the batched one's, the effort to 1e-7 relative.
 */
static void check_scan_paths(void)
{
#define SCAN_SPEC(extra) "{'kind':'control'," O_MODEL ",'strategy':{'type':" \
	"'constant_torque','t_on_periods':50},'periods':100,'transient_periods':40,'scan':" \
	"{'parameter':'value','from':0,'to':0.2,'count':5}" extra "}"
	json_t *b, *s;
	size_t k;

	b = run(SCAN_SPEC(""));
	s = run(SCAN_SPEC(",'integrator':{'hmax':1000}"));
	GB_CHECK(b && s, "the scan on both paths");
	if (b && s) {
		const json_t *eb = at(b, "scan", "exponent"), *es = at(s, "scan", "exponent");
		const json_t *rb = at(b, "scan", "exponent_error"), *rs = at(s, "scan",
									      "exponent_error");
		const json_t *fb = at(b, "scan", "effort_rms"), *fs = at(s, "scan", "effort_rms");

		GB_CHECK(json_is_string(at(b, "accuracy", "batched")) &&
			 at(s, "accuracy", "batched") == NULL, "accuracy.batched on the batched "
			 "path only");
		GB_CHECK(num(b, "cost/tasks") == 2 && num(s, "cost/tasks") == 6, "tasks: 2, 6");
		for (k = 0; k < 5; k++) {
			double x = json_number_value(json_array_get(eb, k));
			double y = json_number_value(json_array_get(es, k));
			double e = hypot(json_number_value(json_array_get(rb, k)),
					 json_number_value(json_array_get(rs, k)));
			double u = json_number_value(json_array_get(fb, k));
			double v = json_number_value(json_array_get(fs, k));

			GB_CHECK_ABS(x, y, 3 * e + 1e-3, "value %zu: batched exponent %g, scalar %g",
				     k, x, y);
			GB_CHECK_ABS(u, v, 1e-7 * fmax(u, 1e-300), "value %zu: effort", k);
		}
	}
	json_decref(b);
	json_decref(s);
#undef SCAN_SPEC
}

/* ---- adaptive, bang-bang, dither --------------------------------------------------- */

static void check_adaptive(void)
{
	json_t *r = run("{'kind':'control'," P_MODEL ",'strategy':{'type':'adaptive',"
			"'parameter':'gamma','epsilon':0.002,'x_s':0.2557,'output':'beta_dot',"
			"'sampled':true},'periods':200,'transient_periods':100}");
	json_t *ref = run("{'kind':'ihb','method':'shooting','q':1,'model':{'gamma':3},"
			  "'initial':[0.101239534189,0.335587040298,0.25569830198],"
			  "'transient_periods':0,'max_points':8}");
	const json_t *sec;

	if (r == NULL || ref == NULL)
		goto out;
	GB_CHECK(json_is_true(at(r, "judgement", "controlled")), "adaptive: %s",
		 json_string_value(at(r, "judgement", "reason")));
	/* x3 of the R+ 1T orbit at gamma 3 is 0.255698302: mu* is within the slope of x3
	 * in gamma (about -2) times the difference to 0.2557 */
	GB_CHECK(fabs(num(r, "parameter/mu_star") - 3) < 1e-5, "mu* = %.10g, not 3",
		 num(r, "parameter/mu_star"));
	GB_CHECK(num(r, "parameter/fixed_mu_star_distance") < 1e-6,
		 "the uncontrolled system at mu* keeps the attractor: %g",
		 num(r, "parameter/fixed_mu_star_distance"));
	sec = at(at(r, "controlled", "section"), "x", NULL);
	GB_CHECK(dist(json_array_get(sec, json_array_size(sec) - 1),
		      json_array_get(json_object_get(ref, "section"), 0)) < 1e-5,
		 "the attractor reached is the R+ 1T orbit at gamma 3");
out:
	json_decref(r);
	json_decref(ref);
}

/* The judgement's check named name, or NULL. */
static const json_t *check_named(const json_t *doc, const char *name)
{
	const json_t *c = at(doc, "judgement", "checks"), *e;
	size_t i;

	json_array_foreach(c, i, e) {
		const char *n = json_string_value(json_object_get(e, "name"));

		if (n != NULL && strcmp(n, name) == 0)
			return e;
	}
	return NULL;
}

/* The continuous law through the API: core's test_adaptive_continuous (x_s = 4.025995945646,
 * the mean of beta over the 1T orbit at gamma 3.041 by Simpson there). */
static void check_adaptive_continuous(void)
{
	json_t *r = run("{'kind':'control','model':{'gamma':3.069},'initial':[0.085788274472,"
			"0.295258439767,0.221746301068],'strategy':{'type':'adaptive',"
			"'parameter':'gamma','epsilon':0.006,'x_s':4.025995945646,"
			"'output':'beta','t_on_periods':20},'periods':100,'transient_periods':50}");

	if (r == NULL)
		return;
	GB_CHECK(json_is_true(at(r, "judgement", "controlled")), "adaptive continuous: %s",
		 json_string_value(at(r, "judgement", "reason")));
	GB_CHECK(fabs(num(r, "parameter/mu_star") - 3.041) < 1e-8, "mu* = %.12g, not 3.041",
		 num(r, "parameter/mu_star"));
	GB_CHECK(num(r, "parameter/fixed_mu_star_distance") < 1e-8,
		 "the uncontrolled system at mu* keeps the attractor: %g",
		 num(r, "parameter/fixed_mu_star_distance"));
	GB_CHECK(check_named(r, "mean_output") == NULL, "no note on beta's mean");
	json_decref(r);
	/* alpha_dot's period mean is 0 on every periodic orbit (k1 > 0): the note says so */
	r = run("{'kind':'control','model':{'gamma':3.069},'initial':[0.085788274472,"
		"0.295258439767,0.221746301068],'strategy':{'type':'adaptive','parameter':"
		"'gamma','epsilon':0.006,'x_s':0,'output':'alpha_dot','t_on_periods':1},"
		"'periods':4,'transient_periods':0}");
	if (r == NULL)
		return;
	GB_CHECK(check_named(r, "mean_output") != NULL &&
		 json_is_true(json_object_get(check_named(r, "mean_output"), "passed")),
		 "the note on alpha_dot's mean");
	json_decref(r);
}

static void check_bang_bang(void)
{
	/* the core's test_control settings (the relay with the rates cancelled is slow or
	 * chatters at 3.077 with K 0.2) */
	json_t *r = run("{'kind':'control','model':{'gamma':3.069},'initial':[0.085788274472,"
			"0.295258439767,0.221746301068],'strategy':{'type':'bang_bang','gain':0.01,"
			"'threshold':0.001,'output':'alpha_dot','channel':'alpha','t_on_periods':20},"
			"'periods':100,'transient_periods':50}");
	const json_t *sw = json_object_get(r, "switching_fraction");
	double last = 0;
	size_t k;

	for (k = 75; k < 100; k++)
		last = fmax(last, json_number_value(json_array_get(sw, k)));
	GB_CHECK(json_array_size(sw) == 100 && last < json_number_value(json_array_get(sw, 0)) / 3,
		 "the switching fraction decays: %g in the last quarter against %g", last,
		 json_number_value(json_array_get(sw, 0)));
	GB_CHECK(num(r, "e_max_last") <= 1e-3 * (1 + 1e-5), "|e| within delta: %.9g",
		 num(r, "e_max_last"));
	GB_CHECK(json_is_number(at(r, "controlled", "exponent")) &&
		 json_is_number(at(r, "controlled", "exponent_error")),
		 "the relay's exponent with its error (core's test_control checks its value)");
	printf("bang-bang: controlled exponent %.6g +- %.2g\n", num(r, "controlled/exponent"),
	       num(r, "controlled/exponent_error"));
	GB_CHECK(num(r, "uncontrolled/exponent") > 0, "chaotic without the relay");
	json_decref(r);
}

/*
 * Bang-bang by the paper's law (law rates: u cancels the mismatch of the rates) at the
 * paper's gamma 2.91 (periodic in this model: the relay stays silent) and at the chaotic
 * 3.069: each runs, |e| stays within delta over the last periods (1e-5 relative, the
 * switch times located on the dense output), and the controlled exponent is null with
 * the reason (a neutral delay equation), a note of the judgement rather than a check
 * that fails; at 3.069 the switching fraction decays below a third of the first
 * period's (measured 0.0344 in the first, at most 0.0095 in the last quarter).
 */
static void check_bang_rates(void)
{
	static const char *const specs[2] = {
		"{'kind':'control','model':{'gamma':2.91},'initial':[1,3,0],'strategy':{'type':"
		"'bang_bang','law':'rates','gain':0.01,'threshold':0.001,'output':'alpha_dot',"
		"'channel':'alpha','t_on_periods':20},'periods':100,'transient_periods':50}",
		"{'kind':'control','model':{'gamma':3.069},'initial':[0.085788274472,"
		"0.295258439767,0.221746301068],'strategy':{'type':'bang_bang','law':'rates',"
		"'gain':0.01,'threshold':0.001,'output':'alpha_dot','channel':'alpha',"
		"'t_on_periods':20},'periods':100,'transient_periods':50}"
	};
	int k;

	for (k = 0; k < 2; k++) {
		json_t *r = run(specs[k]);
		const json_t *why = at(r, "controlled", "exponent_why"), *note = check_named(r, "exponent");
		const json_t *sw = json_object_get(r, "switching_fraction");
		double first = json_number_value(json_array_get(sw, 0)), last = 0;
		size_t i;

		if (r == NULL)
			continue;
		for (i = 75; i < 100; i++)
			last = fmax(last, json_number_value(json_array_get(sw, i)));
		printf("bang-bang, law rates, gamma %s: max |e| %.9g, switching %.4g -> %.4g, "
		       "controlled %s\n", k == 0 ? "2.91" : "3.069", num(r, "e_max_last"), first,
		       last, json_is_true(at(r, "judgement", "controlled")) ? "yes" : "no");
		GB_CHECK(num(r, "e_max_last") <= 1e-3 * (1 + 1e-5), "rates: |e| within delta: %.9g",
			 num(r, "e_max_last"));
		GB_CHECK(json_is_null(at(r, "controlled", "exponent")) &&
			 json_is_null(at(r, "controlled", "exponent_error")) &&
			 json_is_number(at(r, "uncontrolled", "exponent")),
			 "rates: the controlled exponent null, the uncontrolled one a number");
		GB_CHECK(json_is_string(why) && strstr(json_string_value(why), "neutral") != NULL,
			 "rates: the reason for the null exponent: %s",
			 json_is_string(why) ? json_string_value(why) : "(none)");
		GB_CHECK(note != NULL && json_is_true(json_object_get(note, "passed")),
			 "rates: the judgement notes the missing exponent (no failed check)");
		GB_CHECK(k == 0 ? first == 0 && last == 0 : last < first / 3,
			 "rates: the switching fraction %s: %g -> %g", k == 0 ? "stays 0 on the "
			 "periodic attractor" : "decays", first, last);
		GB_CHECK(at(r, "uncontrolled", "exponent_why") == NULL,
			 "the uncontrolled run has its exponent and no reason");
		json_decref(r);
	}
}

/* model.torque in a control job: part of the model, added to the strategy's torque. */
static void check_model_torque(void)
{
	char spec[640];
	json_t *a, *b;
	const json_t *xa, *xb;
	double d = 0;
	size_t k, n;

	snprintf(spec, sizeof spec, "{'kind':'control','model':{'gamma':2.822,'torque':{'type':"
		 "'constant','value':0.05,'t_on':%.17g}},'initial':[0.12065719425,"
		 "0.371906306461,0.284287959965],'strategy':{'type':'constant_torque','value':0,"
		 "'t_on_periods':20},'periods':40,'transient_periods':20}", 20 * T_PERIOD);
	a = run(spec);
	b = run("{'kind':'control'," O_MODEL ",'strategy':{'type':'constant_torque','value':0.05,"
		"'t_on_periods':20},'periods':40,'transient_periods':20}");
	if (a == NULL || b == NULL)
		goto out;
	xa = at(at(a, "controlled", "section"), "x", NULL);
	xb = at(at(b, "controlled", "section"), "x", NULL);
	n = json_array_size(xa);
	for (k = 0; k < n; k++)
		d = fmax(d, dist(json_array_get(xa, k), json_array_get(xb, k)));
	printf("model.torque 0.05 + strategy 0 against strategy 0.05: %zu section points "
	       "%.3g apart, exponents %.9g and %.9g, effort %.3g and %.3g\n", n, d,
	       num(a, "controlled/exponent"), num(b, "controlled/exponent"),
	       num(a, "effort/rms_last"), num(b, "effort/rms_last"));
	GB_CHECK(n > 0 && n == json_array_size(xb) && d <= 1e-12,
		 "the controlled runs' section points equal (1e-12): %.3g", d);
	GB_CHECK_ABS(num(a, "controlled/exponent"), num(b, "controlled/exponent"), 1e-12,
		     "the controlled exponents equal");
	GB_CHECK(num(a, "effort/rms_last") == 0 && fabs(num(b, "effort/rms_last") - 0.05) < 1e-9,
		 "the effort is the strategy's alone");
	GB_CHECK(fabs(num(a, "uncontrolled/exponent") - num(a, "controlled/exponent")) < 1e-12,
		 "the model's torque acts in the uncontrolled run too");
out:
	json_decref(a);
	json_decref(b);
}

/* The largest distance of the last 10 section points of the dithered run to the
 * averaged system's period-1 orbit. */
static double dither_distance(double cycles_per_T, const json_t *avg)
{
	char spec[512];
	json_t *r;
	const json_t *sec, *x0 = json_array_get(at(at(avg, "controlled", "section"), "x", NULL),
						 99);
	double d = 0;
	size_t k, n;

	snprintf(spec, sizeof spec, "{'kind':'control'," O_MODEL ",'strategy':{'type':"
		 "'dither','amplitude':0.5,'frequency':%.17g},'periods':150,"
		 "'transient_periods':50,'exponent':false}", cycles_per_T / T_PERIOD);
	r = run(spec);
	sec = at(at(r, "controlled", "section"), "x", NULL);
	n = json_array_size(sec);
	for (k = n - 10; n >= 10 && k < n; k++)
		d = fmax(d, dist(json_array_get(sec, k), x0));
	json_decref(r);
	return n >= 10 ? d : NAN;
}

static void check_dither(void)
{
	json_t *avg = run("{'kind':'control'," O_MODEL ",'strategy':{'type':'dither',"
			  "'amplitude':0.5,'averaged':true},'periods':150,'transient_periods':50,"
			  "'exponent':false}");
	double d1, d2;

	GB_CHECK(avg && json_is_true(json_object_get(avg, "settled")), "averaged: settled");
	/* 0.3141 off a whole number of cycles per T (whole numbers failed at t_end in an
	 * earlier core/control.c; the dithered system is then not T-periodic either way) */
	d1 = dither_distance(400.3141, avg);
	d2 = dither_distance(1600.3141, avg);
	GB_CHECK(d2 < 5e-3 && d2 < 0.5 * d1, "dithered -> averaged: %g at 400 cycles per T, %g "
		 "at 1600", d1, d2);
	json_decref(avg);
}

int main(void)
{
	double rms;

	check_bad();
	check_canonical();
	rms = check_delayed();
	check_delay_off(rms);
	check_odd_number();
	check_scan();
	check_scan_paths();
	check_adaptive();
	check_adaptive_continuous();
	check_bang_bang();
	check_bang_rates();
	check_model_torque();
	check_dither();
	return gb_test_done();
}
