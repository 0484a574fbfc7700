/*
 * test_basin.c: the basin kind through the api.
 *   - bad specs, each with its status and the JSON pointer of the field at fault
 *     (axes, the cell limit, method, integrator, unknown fields);
 *   - canonical text: method auto is lazy on a section scene, micm on a 3-D grid; a
 *     fixed axis given as a number;
 *   - the 21 x 21 scene x1 = 0, beta over 2 pi, beta_dot in [-3, 3] at gamma 2.9: R+ and
 *     R- (period 1, winding +1 and -1, verified; tests/figures and the core tests find
 *     them), the labels decoded (base64, inflate) against the attractors' cell counts
 *     and the unknown share, fraction + unknown = 1, the sample check off the boundary
 *     (every cell: check_cells >= 441) agreeing;
 *   - a 65 x 65 scene (4 crew tasks): the same text up to "cost" with the tasks run in
 *     order on one thread (gb_job_run), on two threads (tasks 0, 2 and 1, 3), and run
 *     again on the same job (the crew is reset by the reduce), its progress never going
 *     back and reaching the end on one thread (shared progress);
 *   - cancel: a progress function that says stop gives 409 cancelled, and the same job
 *     runs to the same result afterwards;
 *   - given attractors: refusals by element (not an orbit, unstable, repeated points,
 *     from_job without a store); a zoom window against its parent's attractors through
 *     from_job (check_zoom).
 */
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>
#include <zlib.h>

#include "api/api.h"
#include "core/model.h"
#include "core/section.h"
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

static gb_job *parse(const char *s, gb_problem *p)
{
	const char *t = q(s);

	return gb_job_parse(t, strlen(t), p);
}

typedef struct bad {
	const char *spec;
	int status;
	const char *pointer;
} bad;

static const bad bads[] = {
	{"{'kind':'basin','grid':{'beta':{'from':0,'to':1,'count':1}}}", 422,
	 "/grid/beta/count"},
	{"{'kind':'basin','grid':{'beta':{'from':0,'to':1,'count':2.5}}}", 422,
	 "/grid/beta/count"},
	{"{'kind':'basin','grid':{'beta':{'from':1,'to':0,'count':5}}}", 422, "/grid/beta/to"},
	{"{'kind':'basin','grid':{'beta':{'from':0,'count':5}}}", 422, "/grid/beta/to"},
	{"{'kind':'basin','grid':{'beta':{'from':0,'to':1,'count':5,'step':1}}}", 422,
	 "/grid/beta/step"},
	{"{'kind':'basin','grid':{'x1':'zero'}}", 422, "/grid/x1"},
	{"{'kind':'basin','grid':{'z':0}}", 422, "/grid/z"},
	{"{'kind':'basin','grid':{'x1':{'from':-2,'to':2,'count':4001},"
	 "'beta':{'from':-3,'to':3,'count':4001},'beta_dot':{'from':-3,'to':3,'count':3}}}",
	 422, "/grid"},
	{"{'kind':'basin','method':'fast'}", 422, "/method"},
	{"{'kind':'basin','integrator':{'method':'dopri5'}}", 422, "/integrator/method"},
	{"{'kind':'basin','integrator':{'method':'dop853','hmax':0.1}}", 422,
	 "/integrator/hmax"},
	{"{'kind':'basin','capture':0}", 422, "/capture"},
	{"{'kind':'basin','max_periods':5}", 422, "/max_periods"},
	{"{'kind':'basin','check_cells':-1}", 422, "/check_cells"},
	/* a torque must repeat with T from the section time phase T on: t_on <= phase T
	 * (T = 2 pi / 0.12 = 52.4: t_on 30 > 26.2) */
	{"{'kind':'basin','phase':0.5,'model':{'torque':{'type':'constant','value':0.01,"
	 "'t_on':30}}}", 422, "/model/torque/t_on"},
	{"{'kind':'basin','phase':1}", 422, "/phase"},
	{"{'kind':'basin','image_rtol':0.01}", 422, "/image_rtol"},
	{"{'kind':'basin','image_rtol':0}", 422, "/image_rtol"},
	{"{'kind':'basin','phase':-0.1}", 422, "/phase"},
	{"{'kind':'basin','attractors':[[0,0,0]]}", 422, "/attractors/0"},
	{"{'kind':'basin','attractors':[]}", 422, "/attractors"},
	{"{'kind':'basin','attractors':[{'points':[[0,0]]}]}", 422, "/attractors/0/points/0"},
	{"{'kind':'basin','attractors':[{'points':[[0,0,0]],'period':1}]}", 422,
	 "/attractors/0/period"},
	/* the hanging equilibrium is an unstable orbit at gamma 2.9 (basin.h) */
	{"{'kind':'basin','model':{'gamma':2.9},'attractors':[{'points':[[0,0,0]]}]}", 422,
	 "/attractors/0/points"},
	/* R+ (period 1) given as a period-2 orbit: its points repeat */
	{"{'kind':'basin','model':{'gamma':2.9},'attractors':[{'points':[[0.1332869,0.4182723,"
	 "0.3280094],[0.1332869,0.4182723,0.3280094]]}]}", 422, "/attractors/0/points"},
	/* a second element that is no periodic orbit: refused by its index */
	{"{'kind':'basin','model':{'gamma':2.9},'attractors':[{'points':[[0.1332869,0.4182723,"
	 "0.3280094]]},{'points':[[1,2,1]]}]}", 422, "/attractors/1/points"},
	{"{'kind':'basin','attractors':{'from_job':'xyz'}}", 422, "/attractors/from_job"},
	/* gb_job_parse has no store to look the job up in */
	{"{'kind':'basin','attractors':{'from_job':'aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa"
	 "aaaaaaaaaaaaaaaaaaaa'}}", 422, "/attractors/from_job"},
	{"{'kind':'basin','model':{'J11':-1}}", 422, "/model/J11"},
};

static void check_bad(void)
{
	size_t i;

	for (i = 0; i < sizeof bads / sizeof bads[0]; i++) {
		gb_problem p;
		gb_job *j = parse(bads[i].spec, &p);

		GB_CHECK(j == NULL && p.status == bads[i].status &&
			 strcmp(p.pointer, bads[i].pointer) == 0,
			 "bad spec %s: want %d at %s, got %d at %s (%s)", bads[i].spec,
			 bads[i].status, bads[i].pointer, j ? 0 : p.status, j ? "" : p.pointer,
			 j ? "" : p.detail);
		gb_job_free(j);
	}
}

static void check_canonical(void)
{
	gb_problem p;
	gb_job *a = parse("{'kind':'basin','grid':{'x1':0}}", &p);
	gb_job *b = parse("{'kind':'basin','method':'lazy'}", &p);
	gb_job *c = parse("{'kind':'basin','grid':{'x1':{'from':-1,'to':1,'count':3}}}", &p);

	GB_CHECK(a && b && strcmp(gb_job_canonical(a), gb_job_canonical(b)) == 0,
		 "auto is lazy on a section scene");
	GB_CHECK(c && strstr(gb_job_canonical(c), "\"method\":\"micm\"") != NULL,
		 "auto is micm on a 3-D grid: %s", c ? gb_job_canonical(c) : "");
	GB_CHECK(a && strstr(gb_job_canonical(a), "phase") == NULL,
		 "phase 0 (the default) is left out of the canonical text: the ids of "
		 "earlier jobs hold");
	GB_CHECK(a && strstr(gb_job_canonical(a), "\"x1\":0") != NULL,
		 "a fixed axis is a number: %s", a ? gb_job_canonical(a) : "");
	gb_job_free(a);
	gb_job_free(b);
	gb_job_free(c);
}

/* base64 (RFC 4648) into bytes; returns the count or -1. */
static long unbase64(const char *s, unsigned char *out, long cap)
{
	long n = 0;
	unsigned v = 0;
	int bits = 0;

	for (; *s && *s != '='; s++) {
		const char *t = strchr("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
				       "0123456789+/", *s);

		if (t == NULL)
			return -1;
		v = v << 6 | (unsigned)(t - "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuv"
					"wxyz0123456789+/");
		bits += 6;
		if (bits >= 8) {
			bits -= 8;
			if (n >= cap)
				return -1;
			out[n++] = (unsigned char)(v >> bits);
		}
	}
	return n;
}

/* The result of a spec with gb_job_run, as a tree (NULL on failure). */
static json_t *run(const char *spec, char **text)
{
	gb_problem p;
	gb_job *j = parse(spec, &p);
	char *t = NULL;
	size_t len;
	json_t *doc = NULL;

	if (j == NULL) {
		fprintf(stderr, "parse: %s\n", p.detail);
		return NULL;
	}
	if (gb_job_run(j, NULL, NULL, &t, &len, &p) == GB_OK)
		doc = json_loads(t, 0, NULL);
	else
		fprintf(stderr, "run: %s\n", p.detail);
	if (text != NULL)
		*text = t;
	else
		free(t);
	gb_job_free(j);
	return doc;
}

static void check_scene(void)
{
	json_t *d = run("{'kind':'basin','model':{'gamma':2.9},'grid':{'x1':0,"
			"'beta':{'from':-3.141592653589793,'to':3.141592653589793,'count':21},"
			"'beta_dot':{'from':-3,'to':3,'count':21}},'check_cells':441}", NULL);
	json_t *at, *lab;
	unsigned char z[8192], cells[441];
	uLongf nc = sizeof cells;
	long nz, count[4] = { 0 }, k;
	int plus = -1, minus = -1;
	size_t i;
	double sum = 0;

	GB_CHECK(d != NULL, "the 21 x 21 scene runs");
	if (d == NULL)
		return;
	at = json_object_get(d, "attractors");
	GB_CHECK(json_array_size(at) == 2, "two attractors, got %zu", json_array_size(at));
	for (i = 0; i < json_array_size(at); i++) {
		json_t *a = json_array_get(at, i);
		double wnd = json_number_value(json_object_get(a, "winding"));

		GB_CHECK(json_integer_value(json_object_get(a, "id")) == (json_int_t)i + 1,
			 "ids from 1");
		GB_CHECK(strcmp(json_string_value(json_object_get(a, "type")), "periodic") == 0 &&
			 json_integer_value(json_object_get(a, "period")) == 1 &&
			 json_is_true(json_object_get(a, "verified")), "attractor %zu: verified "
			 "period 1", i);
		GB_CHECK(json_number_value(json_object_get(a, "largest_exponent")) < 0,
			 "attractor %zu: a stable orbit has a negative largest exponent", i);
		if (fabs(wnd - 1) < 1e-12)
			plus = (int)i;
		if (fabs(wnd + 1) < 1e-12)
			minus = (int)i;
		sum += json_number_value(json_object_get(a, "fraction"));
	}
	GB_CHECK(plus >= 0 && minus >= 0, "R+ (winding +1) and R- (winding -1)");
	GB_CHECK_ABS(sum + json_number_value(json_object_get(d, "unknown_share")), 1, 1e-12,
		     "fractions and the unknown share add up to 1");
	lab = json_object_get(d, "labels");
	GB_CHECK(strcmp(json_string_value(json_object_get(lab, "dtype")), "uint8") == 0 &&
		 json_integer_value(json_array_get(json_object_get(lab, "shape"), 0)) == 1 &&
		 json_integer_value(json_array_get(json_object_get(lab, "shape"), 1)) == 21 &&
		 json_integer_value(json_array_get(json_object_get(lab, "shape"), 2)) == 21,
		 "labels: uint8, shape [1, 21, 21]");
	nz = unbase64(json_string_value(json_object_get(lab, "data")), z, sizeof z);
	GB_CHECK(nz == json_integer_value(json_object_get(lab, "compressed_bytes")),
		 "base64 gives the compressed bytes");
	GB_CHECK(nz > 0 && uncompress(cells, &nc, z, (uLong)nz) == Z_OK && nc == 441,
		 "inflate gives 441 labels");
	for (k = 0; k < (long)nc; k++)
		if (cells[k] < 4)
			count[cells[k]]++;
	GB_CHECK(count[0] + count[1] + count[2] == 441, "labels 0 (unknown), 1, 2 only");
	for (i = 0; i < json_array_size(at) && i < 2; i++)
		GB_CHECK(count[i + 1] == json_integer_value(json_object_get(
				 json_array_get(at, i), "cells")), "label %zu counts its cells", i + 1);
	GB_CHECK_ABS((double)count[0] / 441, json_number_value(json_object_get(d,
		     "unknown_share")), 1e-15, "label 0 is the unknown share");
	{
		json_t *c = json_object_get(json_object_get(d, "accuracy"), "check");

		GB_CHECK(json_integer_value(json_object_get(c, "cells")) == 441,
			 "every cell checked");
		GB_CHECK(json_number_value(json_object_get(c, "off_boundary_agreement")) == 1,
			 "off the boundary every checked label agrees with true integration");
		GB_CHECK(json_number_value(json_object_get(c, "agreement")) >= 0.97,
			 "labels agree with true integration on >= 97 %% of the cells (coarse "
			 "grid: most cells are on the boundary)");
	}
	GB_CHECK(json_is_object(json_object_get(d, "fractal")), "fractal measures on 21 x 21");
	json_decref(d);
}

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

static size_t before_cost(const char *t)
{
	const char *c = strstr(t, "\"cost\":");

	return c ? (size_t)(c - t) : strlen(t);
}

static int stop_after(double f, void *ctx)
{
	int *n = ctx;

	(void)f;
	return ++*n > 3;
}

/* Progress reports of gb_job_run: how many, how many went back, the last. */
typedef struct prog_log {
	long n, back;
	double last;
} prog_log;

static int prog_record(double f, void *ctx)
{
	prog_log *g = ctx;

	g->back += g->n > 0 && f < g->last;
	g->n++;
	g->last = f;
	return 0;
}

static void check_workers(void)
{
	static const char *spec = "{'kind':'basin','model':{'gamma':2.9},'grid':{'x1':0,"
		"'beta':{'from':-3.141592653589793,'to':3.141592653589793,'count':65},"
		"'beta_dot':{'from':-3,'to':3,'count':65}},'check_cells':100}";
	gb_problem p;
	gb_job *j = parse(spec, &p);
	char *t1 = NULL, *t2 = NULL, *t3 = NULL, *t4 = NULL;
	size_t len;
	int calls = 0;

	GB_CHECK(j != NULL, "65 x 65 parses");
	if (j == NULL)
		return;
	GB_CHECK(gb_job_ntasks(j) == 4, "4 crew tasks, got %zu", gb_job_ntasks(j));
	GB_CHECK(gb_job_run(j, NULL, NULL, &t1, &len, &p) == GB_OK, "one thread");
	t2 = run_two_workers(j);
	{
		prog_log lg = { 0, 0, 0 };

		GB_CHECK(gb_job_run(j, prog_record, &lg, &t3, &len, &p) == GB_OK,
			 "again on one thread");
		GB_CHECK(lg.n > 10 && lg.back == 0, "progress never goes back (%ld of %ld "
			 "reports lower than the one before)", lg.back, lg.n);
		GB_CHECK(lg.last == 1, "progress does not lag: one thread running the 4 "
			 "crew tasks in order (the first does all the work) reports %g last "
			 "(1; the mean over tasks gave 1/4)", lg.last);
	}
	GB_CHECK(t1 && t2 && before_cost(t1) == before_cost(t2) &&
		 memcmp(t1, t2, before_cost(t1)) == 0, "1 and 2 workers: the same result");
	GB_CHECK(t1 && t3 && before_cost(t1) == before_cost(t3) &&
		 memcmp(t1, t3, before_cost(t1)) == 0, "run again: the same result");
	GB_CHECK(gb_job_run(j, stop_after, &calls, &t4, &len, &p) == GB_ECANCELED &&
		 p.status == 409, "a stop from progress: 409 cancelled (got %d)", p.status);
	free(t4);
	t4 = NULL;
	GB_CHECK(gb_job_run(j, NULL, NULL, &t4, &len, &p) == GB_OK && t1 &&
		 before_cost(t1) == before_cost(t4) && memcmp(t1, t4, before_cost(t1)) == 0,
		 "after a cancel the job runs to the same result");
	free(t1);
	free(t2);
	free(t3);
	free(t4);
	gb_job_free(j);
}

/* ---- given attractors: a zoom window against its parent's ------------------------ */

static const char zoom_id[] =
	"0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef";
static char *zoom_parent;            /* the parent job's result text */

static char *zoom_lookup(const char *id, size_t *len, void *ctx)
{
	(void)ctx;
	if (zoom_parent == NULL || strcmp(id, zoom_id) != 0)
		return NULL;
	*len = strlen(zoom_parent);
	return strdup(zoom_parent);
}

/* The labels of a result (ncells bytes into out); the count or -1. */
static long labels_of(const json_t *d, unsigned char *out, long cap)
{
	static unsigned char z[65536];
	const json_t *lab = json_object_get(d, "labels");
	uLongf nc = (uLongf)cap;
	long nz = unbase64(json_string_value(json_object_get(lab, "data")), z, sizeof z);

	if (nz <= 0 || uncompress(out, &nc, z, (uLong)nz) != Z_OK)
		return -1;
	return (long)nc;
}

/* The zoom window's spec, with more members (more: "" or "\"k\":v,"). */
static void zoom_spec(char *out, size_t cap, const char *more)
{
	snprintf(out, cap, "{\"kind\":\"basin\",\"model\":{\"gamma\":2.9},\"grid\":"
		 "{\"x1\":0,\"beta\":{\"from\":1,\"to\":2,\"count\":15},\"beta_dot\":"
		 "{\"from\":-1,\"to\":0,\"count\":15}},\"check_cells\":0,%s\"attractors\":"
		 "{\"from_job\":\"%s\"}}", more, zoom_id);
}

/*
 * The zoom window beta in [1, 2], beta_dot in [-1, 0] (x1 = 0, 15 x 15, gamma 2.9) holds
 * neither R+ nor R-. Its attractors come from the parent job (the 21 x 21 scene over the
 * whole beta circle) through from_job: the canonical text holds their points, they are
 * ids 1 and 2 as in the parent (same winding, points within 1e-8: shooting refines the
 * parent's refined points again), marked given; no cell is unknown. The reference is
 * direct scalar integration (gb_section_run, dop853 at rtol 1e-10, 200 periods) of every
 * 7th cell: the label is the attractor whose point the last section point is within
 * 1e-4 of; off the window's boundary every such label must agree, and >= 90 % overall.
 * A second method (direct, the same given attractors) labels the same cells (>= 97 %,
 * every interior cell). Finally, the parent's attractors under another model (gamma 0.5,
 * where R+- do not exist) are refused at /attractors/0/points.
 */
static void check_zoom(void)
{
	const char *parent = "{'kind':'basin','model':{'gamma':2.9},'grid':{'x1':0,"
		"'beta':{'from':-3.141592653589793,'to':3.141592653589793,'count':21},"
		"'beta_dot':{'from':-3,'to':3,'count':21}},'check_cells':0}";
	char spec[1024], *t = NULL;
	json_t *pd = run(parent, &zoom_parent), *zd = NULL, *dd = NULL, *pat, *zat;
	unsigned char lz[225], ld[225];
	long n, k, agree = 0, inner = 0, inner_agree = 0, same = 0, sampled = 0;
	gb_problem p;
	gb_job *j;
	size_t i;

	GB_CHECK(pd != NULL, "the parent scene runs");
	if (pd == NULL)
		return;
	json_decref(pd);
	pd = json_loads(zoom_parent, 0, NULL);
	zoom_spec(spec, sizeof spec, "");
	j = gb_job_parse_ex(spec, strlen(spec), zoom_lookup, NULL, &p);
	GB_CHECK(j != NULL, "from_job resolved (%s)", j ? "" : p.detail);
	if (j == NULL)
		goto out;
	GB_CHECK(strstr(gb_job_canonical(j), "\"attractors\":[{\"points\":[[") != NULL &&
		 strstr(gb_job_canonical(j), "from_job") == NULL,
		 "the canonical text holds the parent's points: %s", gb_job_canonical(j));
	if (gb_job_run(j, NULL, NULL, &t, NULL, &p) == GB_OK)
		zd = json_loads(t, 0, NULL);
	free(t);
	gb_job_free(j);
	GB_CHECK(zd != NULL, "the zoom runs (%s)", zd ? "" : p.detail);
	if (zd == NULL)
		goto out;
	pat = json_object_get(pd, "attractors");
	zat = json_object_get(zd, "attractors");
	GB_CHECK(json_array_size(pat) == 2 && json_array_size(zat) == 2,
		 "two attractors in the parent and in the zoom (%zu, %zu)",
		 json_array_size(pat), json_array_size(zat));
	for (i = 0; i < json_array_size(zat) && i < json_array_size(pat); i++) {
		json_t *a = json_array_get(zat, i), *b = json_array_get(pat, i);
		int c;

		GB_CHECK(json_is_true(json_object_get(a, "given")) &&
			 !json_is_true(json_object_get(b, "given")), "zoom attractor %zu given", i);
		GB_CHECK(json_number_value(json_object_get(a, "winding")) ==
			 json_number_value(json_object_get(b, "winding")),
			 "id %zu: the parent's winding", i + 1);
		for (c = 0; c < 3; c++)
			GB_CHECK_ABS(json_number_value(json_array_get(json_array_get(
				json_object_get(a, "points"), 0), (size_t)c)),
				json_number_value(json_array_get(json_array_get(
				json_object_get(b, "points"), 0), (size_t)c)), 1e-8,
				"id %zu: the parent's point, component %d", i + 1, c);
	}
	GB_CHECK(json_number_value(json_object_get(zd, "unknown_share")) == 0,
		 "no cell of the window is unknown");
	n = labels_of(zd, lz, sizeof lz);
	GB_CHECK(n == 225, "225 labels");
	if (n != 225)
		goto out;
	for (k = 0; k < n; k += 7) {
		gb_section_spec ss;
		gb_section_result sr;
		long ib = k / 15, id = k % 15;
		double x[3] = { 0, 1 + ib / 14.0, -1 + id / 14.0 }, *y;
		int lab = 0, edge = 0;

		memset(&ss, 0, sizeof ss);
		gb_model_init_paper(&ss.model);
		ss.model.gamma = 2.9;
		memcpy(ss.initial, x, sizeof x);
		ss.transient_periods = 199;
		ss.sample_periods = 1;
		ss.method = &gb_stepper_dop853;
		ss.ode.rtol = 1e-10;
		ss.ode.atol = 1e-12;
		if (gb_section_run(&ss, NULL, NULL, &sr, NULL) != GB_OK) {
			GB_CHECK(0, "cell %ld integrates", k);
			gb_section_result_clear(&sr);
			continue;
		}
		y = sr.end;
		for (i = 0; i < json_array_size(zat); i++) {
			const json_t *pt = json_array_get(json_object_get(json_array_get(zat, i),
									  "points"), 0);
			double d0 = fabs(y[0] - json_number_value(json_array_get(pt, 0)));
			double d1 = fabs(remainder(y[1] - json_number_value(json_array_get(pt, 1)),
						   2 * M_PI));
			double d2 = fabs(y[2] - json_number_value(json_array_get(pt, 2)));

			if (fmax(d0, fmax(d1, d2)) < 1e-4)
				lab = (int)i + 1;
		}
		gb_section_result_clear(&sr);
		edge = (ib > 0 && lz[k - 15] != lz[k]) || (ib < 14 && lz[k + 15] != lz[k]) ||
		       (id > 0 && lz[k - 1] != lz[k]) || (id < 14 && lz[k + 1] != lz[k]);
		sampled++;
		agree += lab == lz[k];
		inner += !edge;
		inner_agree += !edge && lab == lz[k];
	}
	GB_CHECK(inner > 0 && inner_agree == inner, "off the boundary the zoom's labels are "
		 "the direct integration's (%ld of %ld)", inner_agree, inner);
	GB_CHECK(agree >= 0.9 * sampled, "the zoom's labels agree with direct integration on "
		 ">= 90 %% of %ld sampled cells (%ld)", sampled, agree);
	/* a second method against the same given attractors */
	zoom_spec(spec, sizeof spec, "\"method\":\"direct\",");
	j = gb_job_parse_ex(spec, strlen(spec), zoom_lookup, NULL, &p);
	t = NULL;
	if (j != NULL && gb_job_run(j, NULL, NULL, &t, NULL, &p) == GB_OK)
		dd = json_loads(t, 0, NULL);
	free(t);
	gb_job_free(j);
	GB_CHECK(dd != NULL && labels_of(dd, ld, sizeof ld) == 225, "the direct zoom runs");
	if (dd != NULL) {
		for (k = 0; k < 225; k++)
			same += lz[k] == ld[k];
		GB_CHECK(same >= 0.97 * 225, "direct and lazy MICM zooms agree on >= 97 %% of "
			 "the cells (%ld)", same);
	}
	/* another model: the parent's orbits are not its attractors */
	t = (char *)q("{'kind':'basin','model':{'gamma':0.5},'attractors':{'from_job':"
		      "'0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef'}}");
	j = gb_job_parse_ex(t, strlen(t), zoom_lookup, NULL, &p);
	GB_CHECK(j == NULL && p.status == 422 && strcmp(p.pointer, "/attractors/0/points") == 0,
		 "the parent's attractors under gamma 0.5 are refused at /attractors/0/points "
		 "(%d %s: %s)", j ? 0 : p.status, j ? "" : p.pointer, j ? "" : p.detail);
	gb_job_free(j);
	/* another section phase: the parent's points are states of another section */
	t = (char *)q("{'kind':'basin','model':{'gamma':2.9},'phase':0.5,'attractors':"
		      "{'from_job':'0123456789abcdef0123456789abcdef0123456789abcdef0123456789"
		      "abcdef'}}");
	j = gb_job_parse_ex(t, strlen(t), zoom_lookup, NULL, &p);
	GB_CHECK(j == NULL && p.status == 422 && strcmp(p.pointer, "/attractors/from_job") == 0,
		 "the parent's attractors (phase 0) at phase 0.5 are refused at "
		 "/attractors/from_job (%d %s: %s)", j ? 0 : p.status, j ? "" : p.pointer,
		 j ? "" : p.detail);
	gb_job_free(j);
out:
	json_decref(pd);
	json_decref(zd);
	json_decref(dd);
	free(zoom_parent);
	zoom_parent = NULL;
}

int main(void)
{
	check_bad();
	check_canonical();
	check_scene();
	check_workers();
	check_zoom();
	return gb_test_done();
}
