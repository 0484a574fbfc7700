/*
 * test_analyses.c: the bifurcation and lyapunov kinds through the api.
 *   - bad specs, each with its status and JSON pointer;
 *   - canonical text: from/to/count and the same explicit values are one job; key order
 *     and written defaults do not matter; another mode is another job;
 *   - tasks: fixed mode on the scalar path (hmax given) has one task per value, follow
 *     mode one; running the tasks in reverse order and reducing gives the same text as
 *     gb_job_run (up to cost.wall_s), so the result does not depend on which worker ran
 *     which task;
 *   - batched fixed mode (dop853, no hmax: groups of 8 values through the batched
 *     stepper) against the scalar path on 31 values of gamma 2.5 .. 3.1 (300 + 64
 *     periods, rtol 1e-8): see check_batched;
 *   - a lyapunov sweep in fixed mode has one task per group of 8 values (10 values: 2
 *     tasks, each a batched run in SIMD lanes); its tasks in reverse order give the same
 *     text too;
 *   - result fields, periods and windings of a small gamma sweep against the core's own
 *     section run (the core tests check those against Floquet multipliers);
 *   - follow mode's early end of the transient against the whole transient on a reduced
 *     branch (check_early_exit).
 */
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <jansson.h>

#include "api/api.h"
#include "core/section.h"
#include "tests/test.h"

/* Single quotes to double quotes, for readable specs. */
static const char *q(const char *s)
{
	static char buf[4096];
	size_t i;

	for (i = 0; s[i] != '\0' && i + 1 < sizeof buf; i++)
		buf[i] = s[i] == '\'' ? '"' : s[i];
	buf[i] = '\0';
	return buf;
}

typedef struct bad {
	const char *spec;
	int status;
	const char *pointer;
} bad;

static const bad bads[] = {
	{"{'kind':'bifurcation','parameter':'mass'}", 422, "/parameter"},
	{"{'kind':'bifurcation','parameter':3}", 422, "/parameter"},
	{"{'kind':'bifurcation','parameter':'eta'}", 422, "/from"},
	{"{'kind':'bifurcation','count':0}", 422, "/count"},
	{"{'kind':'bifurcation','count':2.5}", 422, "/count"},
	{"{'kind':'bifurcation','count':5000}", 422, "/count"},
	{"{'kind':'bifurcation','values':[2.6,'x']}", 422, "/values/1"},
	{"{'kind':'bifurcation','values':[],'from':2}", 422, "/from"},
	{"{'kind':'bifurcation','values':[]}", 422, "/values"},
	{"{'kind':'bifurcation','parameter':'k1','from':-1,'to':1}", 422, "/from"},
	{"{'kind':'bifurcation','parameter':'J11','values':[0.4,0.01]}", 422, "/values/1"},
	{"{'kind':'bifurcation','mode':'chase'}", 422, "/mode"},
	{"{'kind':'bifurcation','sample_periods':0}", 422, "/sample_periods"},
	{"{'kind':'bifurcation','transient_periods':-1}", 422, "/transient_periods"},
	{"{'kind':'bifurcation','count':2001,'transient_periods':10000}", 422, "/transient_periods"},
	{"{'kind':'bifurcation','wrap':1}", 422, "/wrap"},
	{"{'kind':'bifurcation','period_tol':0}", 422, "/period_tol"},
	{"{'kind':'bifurcation','integrator':{'error':1e-6}}", 422, "/integrator/error"},
	{"{'kind':'bifurcation','integrator':{'method':'rk4','rtol':1e-3}}", 422, "/integrator/rtol"},
	{"{'kind':'bifurcation','integrator':{'method':'dop853','estimate':'full'}}", 422,
	 "/integrator/estimate"},
	{"{'kind':'bifurcation','initial':[0,1e300,0]}", 422, "/initial/1"},
	{"{'kind':'bifurcation','sweep':{}}", 422, "/sweep"},
	{"{'kind':'lyapunov','periods':0}", 422, "/periods"},
	{"{'kind':'lyapunov','blocks':1}", 422, "/blocks"},
	{"{'kind':'lyapunov','renormalize':0}", 422, "/renormalize"},
	{"{'kind':'lyapunov','renormalize':100}", 422, "/renormalize"},
	{"{'kind':'lyapunov','sweep':{'parameter':'gamma','count':3,'step':1}}", 422, "/sweep/step"},
	{"{'kind':'lyapunov','sweep':{'mode':'fixed','values':[2.6,1e9]}}", 422, "/sweep/values/1"},
	{"{'kind':'lyapunov','sweep':[]}", 422, "/sweep"},
	{"{'kind':'lyapunov','from':2}", 422, "/from"},
	{"{'kind':'lyapunov','periods':1000000,'sweep':{'count':100}}", 422, "/periods"},
};

static void check_bad(void)
{
	size_t i;

	for (i = 0; i < sizeof bads / sizeof *bads; i++) {
		const char *s = q(bads[i].spec);
		gb_problem p;
		gb_job *j;

		memset(&p, 0, sizeof p);
		j = gb_job_parse(s, strlen(s), &p);
		GB_CHECK(j == NULL && p.status == bads[i].status &&
			 strcmp(p.pointer, bads[i].pointer) == 0,
			 "%s: got %d %s (%s), want %d %s", bads[i].spec, p.status, p.pointer,
			 p.detail, bads[i].status, bads[i].pointer);
		gb_job_free(j);
	}
}

static char *canon(const char *spec)
{
	const char *s = q(spec);
	gb_problem p;
	gb_job *j = gb_job_parse(s, strlen(s), &p);
	char *c;

	GB_CHECK(j != NULL, "%s parses (%s)", spec, j ? "" : p.detail);
	if (j == NULL)
		return NULL;
	c = strdup(gb_job_canonical(j));
	gb_job_free(j);
	return c;
}

static void check_canonical(void)
{
	char *a = canon("{'kind':'bifurcation','from':2.5,'to':3,'count':3}");
	char *b = canon("{'values':[2.5,2.75,3.0],'kind':'bifurcation','mode':'follow',"
			"'parameter':'gamma','transient_periods':300,'sample_periods':64,"
			"'wrap':true,'lyapunov':false,'initial':[1,3,0],"
			"'integrator':{'method':'dop853','rtol':1e-8,'atol':1e-10}}");
	char *c = canon("{'kind':'bifurcation','from':2.5,'to':3,'count':3,'mode':'fixed'}");
	char *d = canon("{'kind':'lyapunov','renormalize':1.6362461737446841}");
	char *e = canon("{'kind':'lyapunov'}");
	char *f = canon(a ? a : "{}");

	GB_CHECK(a && b && strcmp(a, b) == 0, "same bifurcation, same text:\n %s\n %s", a, b);
	GB_CHECK(a && c && strcmp(a, c) != 0, "fixed mode is another job");
	GB_CHECK(d && e && strcmp(d, e) == 0, "renormalize T/32 written out is the default");
	GB_CHECK(a && f && strcmp(a, f) == 0, "canonical text re-parses to itself");
	free(a);
	free(b);
	free(c);
	free(d);
	free(e);
	free(f);
}

static gb_job *parse(const char *spec)
{
	const char *s = q(spec);
	gb_problem p;
	gb_job *j = gb_job_parse(s, strlen(s), &p);

	GB_CHECK(j != NULL, "%s parses (%s)", spec, j ? "" : p.detail);
	return j;
}

/* The text up to "cost" (wall_s differs between runs). */
static size_t before_cost(const char *t)
{
	const char *c = strstr(t, "\"cost\":");

	return c ? (size_t)(c - t) : strlen(t);
}

static void check_tasks(void)
{
	gb_job *j = parse("{'kind':'bifurcation','from':2.6,'to':2.9,'count':4,"
			  "'transient_periods':100,'sample_periods':16,'mode':'fixed',"
			  "'integrator':{'method':'dop853','rtol':1e-8,'atol':1e-10,'hmax':1000}}");
	gb_job *jf = parse("{'kind':'bifurcation','from':2.6,'to':2.9,'count':4,"
			   "'transient_periods':100,'sample_periods':16}");
	gb_task_result *r[4];
	gb_problem p;
	char *t1 = NULL, *t2 = NULL;
	size_t i, n1 = 0, n2 = 0;
	json_t *doc;

	if (j == NULL || jf == NULL)
		return;
	GB_CHECK(gb_job_ntasks(j) == 4 && gb_job_ntasks(jf) == 1, "tasks: fixed 4, follow 1");
	GB_CHECK(gb_job_run(j, NULL, NULL, &t1, &n1, &p) == GB_OK, "run (%s)", p.detail);
	for (i = 4; i-- > 0;)             /* reverse order, as another scheduler might */
		GB_CHECK(gb_job_run_task(j, i, NULL, NULL, &r[i], &p) == GB_OK, "task %zu", i);
	GB_CHECK(gb_job_reduce(j, r, &t2, &n2, &p) == GB_OK, "reduce");
	GB_CHECK(t1 && t2 && before_cost(t1) == before_cost(t2) &&
		 memcmp(t1, t2, before_cost(t1)) == 0, "same result whatever the task order");
	for (i = 0; i < 4; i++)
		gb_task_result_free(r[i]);
	doc = t1 ? json_loads(t1, 0, NULL) : NULL;
	GB_CHECK(doc != NULL, "result is JSON");
	if (doc != NULL) {
		json_t *per = json_object_get(doc, "period"), *pts = json_object_get(doc, "points");
		json_t *win = json_object_get(doc, "winding");

		GB_CHECK(strcmp(json_string_value(json_object_get(doc, "parameter")), "gamma") == 0,
			 "parameter");
		GB_CHECK(json_array_size(per) == 4 && json_array_size(pts) == 4 &&
			 json_array_size(json_array_get(pts, 0)) == 16, "4 values of 16 points");
		/* gamma 2.7: period 2, gamma 2.9: period 1 rotating (core tests: Floquet) */
		GB_CHECK(json_integer_value(json_array_get(per, 1)) == 2, "2.7 is period 2");
		GB_CHECK(json_integer_value(json_array_get(per, 3)) == 1, "2.9 is period 1");
		GB_CHECK_ABS(json_number_value(json_array_get(win, 3)), -1.0, 1e-9, "2.9 winds -1");
		{
			size_t k;
			int wrapped = 1;

			for (k = 0; k < 16; k++) {
				double b = json_number_value(json_array_get(json_array_get(
					json_array_get(pts, 3), k), 1));

				wrapped &= b > -M_PI && b <= M_PI;
			}
			GB_CHECK(wrapped, "beta wrapped into (-pi, pi]");
		}
		GB_CHECK(json_object_get(doc, "lyapunov_max") == NULL, "no exponent unless asked");
		/* the winding as a fraction at a period, the reason at 0, p_max = 16 / 2 */
		GB_CHECK(json_integer_value(json_object_get(doc, "period_max")) == 8, "period_max 8");
		GB_CHECK(json_integer_value(json_array_get(json_object_get(doc,
			 "winding_numerator"), 3)) == -1 && json_integer_value(json_array_get(
			 json_object_get(doc, "winding_denominator"), 3)) == 1, "2.9 winds -1/1");
		GB_CHECK(json_integer_value(json_array_get(json_object_get(doc,
			 "winding_numerator"), 1)) == 0 && json_integer_value(json_array_get(
			 json_object_get(doc, "winding_denominator"), 1)) == 2, "2.7 winds 0/2");
		for (i = 0; i < 4; i++) {
			json_int_t pi = json_integer_value(json_array_get(per, i));
			const char *why = json_string_value(json_array_get(json_object_get(doc,
							   "period_reason"), i));

			GB_CHECK(why && strcmp(why, pi > 0 ? "found" : "none-up-to-limit") == 0 &&
				 json_integer_value(json_array_get(json_object_get(doc,
				 "winding_denominator"), i)) == pi, "value %zu: reason %s, "
				 "denominator = period %d", i, why ? why : "(none)", (int)pi);
		}
		json_decref(doc);
	}
	free(t1);
	free(t2);
	gb_job_free(j);
	gb_job_free(jf);
}

static double now_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Tasks t, t + 2, t + 4, ... of a job: one of two workers. */
typedef struct worker2 {
	const gb_job *job;
	gb_task_result **res;
	size_t first;
	int failed;
} worker2;

static void *worker2_run(void *arg)
{
	worker2 *w = arg;
	size_t i, n = gb_job_ntasks(w->job);
	gb_problem p;

	for (i = w->first; i < n; i += 2)
		if (gb_job_run_task(w->job, i, NULL, NULL, &w->res[i], &p) != GB_OK)
			w->failed = 1;
	return NULL;
}

/* The result text of job with its tasks on two threads; NULL on failure. */
static char *run_two_workers(const gb_job *job)
{
	size_t n = gb_job_ntasks(job), i, len;
	gb_task_result **res = calloc(n, sizeof *res);
	worker2 w[2] = { { job, res, 0, 0 }, { job, res, 1, 0 } };
	pthread_t th[2];
	gb_problem p;
	char *text = NULL;
	int k, ok = res != NULL;

	for (k = 0; ok && k < 2; k++)
		ok = pthread_create(&th[k], NULL, worker2_run, &w[k]) == 0;
	for (k = 0; res != NULL && k < 2; k++)
		pthread_join(th[k], NULL);
	if (ok && !w[0].failed && !w[1].failed &&
	    gb_job_reduce(job, res, &text, &len, &p) != GB_OK)
		text = NULL;
	for (i = 0; res != NULL && i < n; i++)
		gb_task_result_free(res[i]);
	free(res);
	return text;
}

/* Max-norm distance of two section points (JSON rows), beta modulo 2 pi. */
static double row_dist(const json_t *a, const json_t *b)
{
	double d = 0;
	size_t k;

	for (k = 0; k < 3; k++) {
		double e = json_number_value(json_array_get(a, k)) -
			   json_number_value(json_array_get(b, k));

		d = fmax(d, fabs(k == 1 ? remainder(e, 2 * M_PI) : e));
	}
	return d;
}

/*
 * Two samples of one period-p orbit: the max distance of a[q] and b[q + s] minimised
 * over the shifts s in 0 .. p - 1 (a slow or chaotic transient may reach the same cycle
 * at another of its phases: measured at gamma 2.85, period 20).
 */
static double cycle_dist(const json_t *a, const json_t *b, long p)
{
	size_t n = json_array_size(a), q;
	double best = INFINITY;
	long sh;

	for (sh = 0; sh < p; sh++) {
		double d = 0;

		for (q = 0; q + (size_t)sh < n; q++)
			d = fmax(d, row_dist(json_array_get(a, q), json_array_get(b, q + (size_t)sh)));
		best = fmin(best, d);
	}
	return best;
}

typedef struct cancel_rec {
	int calls;
	double t_stop;
} cancel_rec;

static int cancel_third(double f, void *ctx)
{
	cancel_rec *c = ctx;

	(void)f;
	if (++c->calls == 3) {
		c->t_stop = now_s();
		return 1;
	}
	return 0;
}

/*
 * Batched fixed mode against the scalar path (the same spec with hmax = 1000: the batch
 * has no hmax, and hmax above T never binds, so that is gb_section_run's run; checked
 * bitwise on one value against gb_section_run itself). 31 values of gamma 2.5 .. 3.1,
 * 300 + 64 periods, dop853 rtol 1e-8, atol 1e-10: periodic, chaotic and rotating
 * values. The lanes agree with the scalar runs to the tolerance's global error, not
 * bitwise, so:
 *   - periods and winding fractions equal at every value, except where either run is
 *     not converged: a period whose residual is within a factor 10 of period_tol, or a
 *     period 0 whose best candidate's residual is (at most 2 such values; measured:
 *     none, every period equal);
 *   - where periodic, the windings within 1e-9 and the section points within 1e-6 (the
 *     period tolerance) as the same cycle (cycle_dist: measured max about 5e-9);
 *   - rhs_evals within 2% of the scalar path's (the lanes take about its steps; the
 *     counts are the lanes' own, see core/batch.h);
 *   - ntasks = ceil(31 / 8) = 4; the result text is the same for one worker
 *     (gb_job_run) and two (tasks on two threads, then gb_job_reduce), up to cost;
 *   - a cancel from the progress callback ends the run with GB_ECANCELED within 100 ms;
 *   - with lyapunov, the exponents of 4 values agree with the scalar path's within
 *     3 standard errors + 1e-3 (they start from first samples 1e-8 apart).
 */
static void check_batched(void)
{
	const char *base = "{'kind':'bifurcation','from':2.5,'to':3.1,'count':31,"
			   "'transient_periods':300,'sample_periods':64,'mode':'fixed'";
	char sb[512], ss[512];
	gb_job *jb, *js;
	gb_problem p;
	char *tb = NULL, *ts = NULL, *t2 = NULL;
	size_t nb = 0, ns = 0, i;
	json_t *db = NULL, *ds = NULL;
	int marginal = 0;
	double emax = 0, wmax = 0;

	snprintf(sb, sizeof sb, "%s}", base);
	snprintf(ss, sizeof ss, "%s,'integrator':{'method':'dop853','rtol':1e-8,'atol':1e-10,"
		 "'hmax':1000}}", base);
	jb = parse(sb);
	js = parse(ss);
	if (jb == NULL || js == NULL)
		goto out;
	GB_CHECK(gb_job_ntasks(jb) == 4 && gb_job_ntasks(js) == 31,
		 "tasks: batched ceil(31 / 8) = 4, scalar 31 (got %zu, %zu)", gb_job_ntasks(jb),
		 gb_job_ntasks(js));
	GB_CHECK(gb_job_run(jb, NULL, NULL, &tb, &nb, &p) == GB_OK, "batched run (%s)", p.detail);
	GB_CHECK(gb_job_run(js, NULL, NULL, &ts, &ns, &p) == GB_OK, "scalar run (%s)", p.detail);
	t2 = run_two_workers(jb);
	GB_CHECK(tb && t2 && before_cost(tb) == before_cost(t2) &&
		 memcmp(tb, t2, before_cost(tb)) == 0, "batched: 1 and 2 workers, same result");
	db = tb ? json_loads(tb, 0, NULL) : NULL;
	ds = ts ? json_loads(ts, 0, NULL) : NULL;
	GB_CHECK(db && ds, "results are JSON");
	if (db == NULL || ds == NULL)
		goto out;
	{
		json_t *ab = json_object_get(db, "accuracy"), *as = json_object_get(ds, "accuracy");
		const char *m = json_string_value(json_object_get(ab, "batched"));
		double cb = (double)json_integer_value(json_object_get(json_object_get(db, "cost"),
								       "rhs_evals"));
		double cs = (double)json_integer_value(json_object_get(json_object_get(ds, "cost"),
								       "rhs_evals"));

		printf("batched: accuracy.batched \"%s\"; rhs_evals %.0f, scalar %.0f\n",
		       m ? m : "(none)", cb, cs);
		GB_CHECK(m != NULL && strncmp(m, "dop853 (batched, ", 17) == 0,
			 "accuracy names the batched method");
		GB_CHECK(json_object_get(as, "batched") == NULL, "scalar path: no batched field");
		GB_CHECK(json_integer_value(json_object_get(json_object_get(db, "cost"), "tasks"))
			 == 4, "cost.tasks 4");
		GB_CHECK_REL(cb, cs, 2e-2, "rhs_evals within 2%% of the scalar path's");
	}
	for (i = 0; i < 31; i++) {
		json_int_t pb = json_integer_value(json_array_get(json_object_get(db, "period"), i));
		json_int_t ps = json_integer_value(json_array_get(json_object_get(ds, "period"), i));
		double rb = json_number_value(json_array_get(json_object_get(db, "residual"), i));
		double rs = json_number_value(json_array_get(json_object_get(ds, "residual"), i));
		double wb = json_number_value(json_array_get(json_object_get(db, "winding"), i));
		double ws = json_number_value(json_array_get(json_object_get(ds, "winding"), i));
		json_int_t nb_ = json_integer_value(json_array_get(
			json_object_get(db, "winding_numerator"), i));
		json_int_t ns_ = json_integer_value(json_array_get(
			json_object_get(ds, "winding_numerator"), i));
		const double tol = GB_SECTION_TOL_DEFAULT;

		if (pb != ps) {
			int m = fmax(rb, rs) > tol / 10 && fmin(rb, rs) < 10 * tol;

			printf("gamma %.2f: period %d batched, %d scalar, residuals %.2e %.2e (%s)\n",
			       2.5 + 0.02 * (double)i, (int)pb, (int)ps, rb, rs,
			       m ? "not converged" : "MISMATCH");
			GB_CHECK(m, "value %zu: periods %d and %d differ on a converged run", i,
				 (int)pb, (int)ps);
			marginal++;
			continue;
		}
		if (pb > 0) {
			double d = cycle_dist(json_array_get(json_object_get(db, "points"), i),
					      json_array_get(json_object_get(ds, "points"), i), (long)pb);

			emax = fmax(emax, d);
			wmax = fmax(wmax, fabs(wb - ws));
			GB_CHECK(nb_ == ns_, "value %zu: winding %d/%d = %d/%d", i, (int)nb_, (int)pb,
				 (int)ns_, (int)ps);
			GB_CHECK(d <= 1e-6, "value %zu (period %d): points within 1e-6 (%.3g)", i,
				 (int)pb, d);
			GB_CHECK_ABS(wb, ws, 1e-9, "value %zu: winding", i);
		}
	}
	printf("batched vs scalar, 31 values: %d not converged, periodic points within %.3g, "
	       "windings within %.3g\n", marginal, emax, wmax);
	GB_CHECK(marginal <= 2, "at most 2 unconverged values (%d)", marginal);
	{
		/* the scalar path is gb_section_run's run: gamma 2.9 (value 20) bitwise */
		gb_section_spec sp;
		gb_section_result r;
		json_t *pts = json_array_get(json_object_get(ds, "points"), 20);
		double d = 0;
		long k;

		memset(&sp, 0, sizeof sp);
		gb_model_init_paper(&sp.model);
		sp.model.gamma = json_number_value(json_array_get(json_object_get(ds, "values"), 20));
		sp.initial[0] = 1;
		sp.initial[1] = 3;
		sp.transient_periods = 300;
		sp.sample_periods = 64;
		sp.method = &gb_stepper_dop853;
		sp.ode.rtol = 1e-8;
		sp.ode.atol = 1e-10;
		GB_CHECK(gb_section_run(&sp, NULL, NULL, &r, NULL) == GB_OK, "gb_section_run");
		for (k = 0; k < r.n; k++) {
			json_t *row = json_array_get(pts, (size_t)k);
			double b = remainder(r.x[3 * k + 1], 2 * M_PI);

			d = fmax(d, fabs(json_number_value(json_array_get(row, 0)) - r.x[3 * k]));
			d = fmax(d, fabs(json_number_value(json_array_get(row, 1)) -
					 (b == -M_PI ? M_PI : b)));
			d = fmax(d, fabs(json_number_value(json_array_get(row, 2)) - r.x[3 * k + 2]));
		}
		GB_CHECK(d == 0, "hmax 1000 is gb_section_run's run (%.3g)", d);
		gb_section_result_clear(&r);
	}
	{
		cancel_rec c = { 0, 0 };
		char *tc = NULL;
		gb_status rc = gb_job_run(jb, cancel_third, &c, &tc, NULL, &p);
		double lat = now_s() - c.t_stop;

		printf("batched: cancelled %.3f ms after the request\n", 1e3 * lat);
		GB_CHECK(rc == GB_ECANCELED && c.calls == 3 && lat < 0.1,
			 "cancel: GB_ECANCELED within 100 ms (%d, %.3f s)", (int)rc, lat);
		free(tc);
	}
	{
		gb_job *lb = parse("{'kind':'bifurcation','values':[2.6,2.7,2.8,2.9],"
				   "'transient_periods':100,'sample_periods':32,'mode':'fixed',"
				   "'lyapunov':true}");
		gb_job *ls = parse("{'kind':'bifurcation','values':[2.6,2.7,2.8,2.9],"
				   "'transient_periods':100,'sample_periods':32,'mode':'fixed',"
				   "'lyapunov':true,'integrator':{'method':'dop853','rtol':1e-8,"
				   "'atol':1e-10,'hmax':1000}}");
		char *a = NULL, *b = NULL;
		json_t *ja, *jl;

		if (lb && ls && gb_job_run(lb, NULL, NULL, &a, NULL, &p) == GB_OK &&
		    gb_job_run(ls, NULL, NULL, &b, NULL, &p) == GB_OK) {
			ja = json_loads(a, 0, NULL);
			jl = json_loads(b, 0, NULL);
			for (i = 0; ja && jl && i < 4; i++) {
				double la = json_number_value(json_array_get(json_object_get(ja,
							"lyapunov_max"), i));
				double ll = json_number_value(json_array_get(json_object_get(jl,
							"lyapunov_max"), i));
				double ea = json_number_value(json_array_get(json_object_get(ja,
							"lyapunov_max_error"), i));
				double el = json_number_value(json_array_get(json_object_get(jl,
							"lyapunov_max_error"), i));

				printf("lyapunov at value %zu: batched start %.5f +- %.5f, scalar "
				       "%.5f +- %.5f\n", i, la, ea, ll, el);
				GB_CHECK_ABS(la, ll, 3 * fmax(ea, el) + 1e-3, "value %zu: exponent", i);
			}
			GB_CHECK(ja && jl, "lyapunov results");
			json_decref(ja);
			json_decref(jl);
		} else {
			GB_CHECK(0, "lyapunov runs (%s)", p.detail);
		}
		free(a);
		free(b);
		gb_job_free(lb);
		gb_job_free(ls);
	}
out:
	json_decref(db);
	json_decref(ds);
	free(tb);
	free(ts);
	free(t2);
	gb_job_free(jb);
	gb_job_free(js);
}

static void check_lyapunov(void)
{
	gb_job *j = parse("{'kind':'lyapunov','model':{'gamma':2.9},'transient_periods':100,"
			  "'periods':100}");
	gb_job *js = parse("{'kind':'lyapunov','transient_periods':50,'periods':50,"
			   "'sweep':{'values':[2.7,2.9],'mode':'fixed'}}");
	gb_job *j10 = parse("{'kind':'lyapunov','transient_periods':50,'periods':50,"
			    "'sweep':{'from':2.6,'to':2.9,'count':10,'mode':'fixed'}}");
	gb_task_result *r[2];
	gb_problem p;
	char *t = NULL, *t2 = NULL;
	size_t i;
	json_t *doc;

	if (j == NULL || js == NULL || j10 == NULL)
		return;
	GB_CHECK(gb_job_ntasks(j) == 1 && gb_job_ntasks(js) == 1 && gb_job_ntasks(j10) == 2,
		 "tasks: 1, 1 group of 2 values, 2 groups of 8 and 2 values");
	GB_CHECK(gb_job_run(j10, NULL, NULL, &t, NULL, &p) == GB_OK, "run (%s)", p.detail);
	for (i = 2; i-- > 0;)             /* reverse order, as another scheduler might */
		GB_CHECK(gb_job_run_task(j10, i, NULL, NULL, &r[i], &p) == GB_OK, "task %zu", i);
	GB_CHECK(gb_job_reduce(j10, r, &t2, NULL, &p) == GB_OK, "reduce");
	GB_CHECK(t && t2 && before_cost(t) == before_cost(t2) &&
		 memcmp(t, t2, before_cost(t)) == 0, "lyapunov sweep: same result whatever the "
		 "task order");
	for (i = 0; i < 2; i++)
		gb_task_result_free(r[i]);
	free(t);
	free(t2);
	t = NULL;
	gb_job_free(j10);
	GB_CHECK(gb_job_run(j, NULL, NULL, &t, NULL, &p) == GB_OK, "lyapunov runs (%s)", p.detail);
	doc = t ? json_loads(t, 0, NULL) : NULL;
	if (doc != NULL) {
		json_t *ex = json_object_get(doc, "exponents"), *sr = json_object_get(doc, "sum_rule");

		GB_CHECK(json_array_size(ex) == 3 && json_array_size(json_object_get(doc, "error")) == 3,
			 "three exponents and errors");
		GB_CHECK(json_number_value(json_array_get(ex, 0)) >=
			 json_number_value(json_array_get(ex, 1)), "largest first");
		GB_CHECK(json_number_value(json_array_get(ex, 0)) < 0, "2.9 is periodic: negative");
		GB_CHECK(fabs(json_number_value(json_object_get(sr, "difference"))) < 1e-6,
			 "sum rule holds");
		json_decref(doc);
	}
	free(t);
	t = NULL;
	GB_CHECK(gb_job_run(js, NULL, NULL, &t, NULL, &p) == GB_OK, "sweep runs (%s)", p.detail);
	doc = t ? json_loads(t, 0, NULL) : NULL;
	GB_CHECK(doc && json_array_size(json_object_get(doc, "exponents")) == 2 &&
		 json_array_size(json_array_get(json_object_get(doc, "exponents"), 0)) == 3,
		 "sweep: a row of three per value");
	json_decref(doc);
	free(t);
	gb_job_free(j);
	gb_job_free(js);
}

/* A store of one finished ihb job, for from_job. */
static const char fake_id[] =
	"0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef";

static char *fake_lookup(const char *id, size_t *len, void *ctx)
{
	const char *doc = "{\"kind\":\"ihb\",\"q\":1,\"winding\":-1,\"coefficients\":"
			  "{\"x1\":[0.1,0.02,0.03],\"x2\":[0.5,-0.4,0.2],\"x3\":[0,0.1,0.2]}}";
	char *t;

	(void)ctx;
	if (strcmp(id, fake_id) != 0)
		return NULL;
	t = strdup(doc);
	*len = strlen(doc);
	return t;
}

static void check_from_job(void)
{
	char spec[256];
	gb_problem p;
	gb_job *j;

	snprintf(spec, sizeof spec, "{\"kind\":\"ihb\",\"harmonics\":1,\"from_job\":\"%s\"}",
		 fake_id);
	memset(&p, 0, sizeof p);
	j = gb_job_parse(spec, strlen(spec), &p);
	GB_CHECK(j == NULL && p.status == 422 && strcmp(p.pointer, "/from_job") == 0,
		 "from_job without a store is refused (%s)", p.detail);
	j = gb_job_parse_ex(spec, strlen(spec), fake_lookup, NULL, &p);
	GB_CHECK(j != NULL, "from_job resolved (%s)", j ? "" : p.detail);
	if (j != NULL) {
		const char *c = gb_job_canonical(j);

		GB_CHECK(strstr(c, "\"coefficients\":{") && strstr(c, "\"winding\":-1") &&
			 !strstr(c, "from_job") && !strstr(c, "\"x3\""),
			 "the canonical text holds the coefficients and winding: %s", c);
		gb_job_free(j);
	}
	snprintf(spec, sizeof spec, "{\"kind\":\"ihb\",\"from_job\":\"%.63s0\"}", fake_id);
	j = gb_job_parse_ex(spec, strlen(spec), fake_lookup, NULL, &p);
	GB_CHECK(j == NULL && p.status == 422 && strcmp(p.pointer, "/from_job") == 0,
		 "an unknown job is refused");
	j = gb_job_parse_ex(q("{'kind':'ihb','from_job':'xyz'}"), strlen(q("{'kind':'ihb','from_job':'xyz'}")),
			    fake_lookup, NULL, &p);
	GB_CHECK(j == NULL && strcmp(p.pointer, "/from_job") == 0, "a bad id is refused");
	j = gb_job_parse_ex(q("{'kind':'lyapunov','from_job':'xyz'}"),
			    strlen(q("{'kind':'lyapunov','from_job':'xyz'}")), fake_lookup, NULL, &p);
	GB_CHECK(j == NULL && strcmp(p.pointer, "/from_job") == 0, "other kinds: unknown field");
}

/*
 * transient_exit "early" (the default) against "full" on a reduced branch: gamma 3.02 ..
 * 3.065 in 10 values from a state of the paper's branch from (1, 3, 0) (its end at
 * 3.015), period 1, the doubling to 2 near 3.052 and to 4 near 3.064, where the section
 * points settle slowly (core/section.h's linear test must then hold with multipliers
 * near its cut, or refuse);
 * taylor at rtol 1e-6 (the diagram's fastest setting, `gimbal bench analyses`), so
 * settle_tol = min(period_tol, rtol) / 10 = 1e-7. Every value periodic on both paths (no
 * chaos: a chaotic value amplifies any difference of its start). Checks: the same period
 * everywhere; at each value the points within settle_tol plus both runs' periodicity
 * residuals (each sample scatters about the cycle by its residual; measured: points
 * within 6.9e-8 of the whole transient's); the early path
 * integrated less than half the transient periods (measured 396 of 3000), every value at
 * least 13 (two windows of 6 periods and p), none redone; the full path 300 at each.
 */
#define EARLY_BASE "{'kind':'bifurcation','from':3.02,'to':3.065,'count':10," \
		   "'mode':'follow','initial':[0.082241319691,0.285086408924,0.214898903595]," \
		   "'integrator':{'method':'taylor','rtol':1e-6,'atol':1e-8}%s}"
static void check_early_exit(void)
{
	char spec[512], *ta = NULL, *tb = NULL;
	gb_job *ja, *jb;
	gb_problem p;
	json_t *a = NULL, *b = NULL;
	double dmax = 0;
	long used = 0;
	size_t i, k;

	snprintf(spec, sizeof spec, EARLY_BASE, "");
	ja = parse(spec);
	snprintf(spec, sizeof spec, EARLY_BASE, ",'transient_exit':'full'");
	jb = parse(spec);
	if (ja == NULL || jb == NULL || gb_job_run(ja, NULL, NULL, &ta, NULL, &p) != GB_OK ||
	    gb_job_run(jb, NULL, NULL, &tb, NULL, &p) != GB_OK) {
		GB_CHECK(0, "early and full branches run");
		goto done;
	}
	a = json_loads(ta, 0, NULL);
	b = json_loads(tb, 0, NULL);
	for (i = 0; a != NULL && b != NULL && i < 10; i++) {
		json_int_t pa = json_integer_value(json_array_get(json_object_get(a, "period"), i));
		json_int_t pb = json_integer_value(json_array_get(json_object_get(b, "period"), i));
		json_int_t ua = json_integer_value(json_array_get(json_object_get(a,
						"transient_periods_used"), i));
		json_int_t ub = json_integer_value(json_array_get(json_object_get(b,
						"transient_periods_used"), i));
		json_t *xa = json_array_get(json_object_get(a, "points"), i);
		json_t *xb = json_array_get(json_object_get(b, "points"), i);
		double ra = json_number_value(json_array_get(json_object_get(a, "residual"), i));
		double rb = json_number_value(json_array_get(json_object_get(b, "residual"), i));
		double d = 0;

		GB_CHECK(pa == pb && pa > 0, "value %zu: period %d early, %d full", i, (int)pa,
			 (int)pb);
		GB_CHECK(ua >= 13 && ua <= 300 && ub == 300, "value %zu: transient %d early, %d "
			 "full", i, (int)ua, (int)ub);
		used += (long)ua;
		for (k = 0; k < json_array_size(xb); k++)
			d = fmax(d, row_dist(json_array_get(xa, k), json_array_get(xb, k)));
		GB_CHECK(d <= 1e-7 + ra + rb, "value %zu: early points within 1e-7 + %.3g + %.3g "
			 "of full (%.3g)", i, ra, rb, d);
		dmax = fmax(dmax, d);
	}
	printf("early transient end: %ld of 3000 transient periods, points within %.3g of "
	       "the whole transient's\n", used, dmax);
	GB_CHECK(used < 1500, "early end used %ld < 1500 transient periods", used);
	GB_CHECK(json_integer_value(json_object_get(json_object_get(a, "cost"),
						    "transient_redone")) == 0, "none redone");
	GB_CHECK(strncmp(json_string_value(json_object_get(json_object_get(b, "accuracy"),
				"transient_exit")), "full", 4) == 0, "full says full");
done:
	json_decref(a);
	json_decref(b);
	free(ta);
	free(tb);
	gb_job_free(ja);
	gb_job_free(jb);
}

int main(void)
{
	check_early_exit();
	check_from_job();
	check_bad();
	check_canonical();
	check_tasks();
	check_batched();
	check_lyapunov();
	return gb_test_done();
}
