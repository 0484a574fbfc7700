/*
 * ihb.c: the ihb job: one periodic solution of period q T by incremental harmonic
 * balance (core/ihb.h) or by shooting (core/shooting.h), with its stability.
 *
 *   {"kind":"ihb", "model":{..}, "q":1, "method":"ihb"|"shooting",
 *    "harmonics":N (omitted: grown 64, 96, 144, ... until the truncation estimate is
 *    at most truncation_tol), "truncation_tol":1e-6, "winding":w (omitted: from the guess),
 *    "initial":[1,3,0], "transient_periods":300, "guess":"trajectory"|"shooting",
 *    "coefficients":{"x1":[a0,a1,b1,..],"x2":[..]}, "tol":1e-10, "max_points":512,
 *    "hill_harmonics":96, "integrator":{"method":"dop853","rtol":1e-12,"atol":1e-14}}
 *
 * The guess: the trajectory from initial over q T after transient_periods, Fourier
 * transformed; with "guess":"shooting" first Newton on the stroboscopic map from there
 * (the way to an unstable orbit); or the given coefficients (x2's periodic part; x3 is
 * x2's derivative). One task: the solution is one Newton iteration, not a sweep.
 */
#include "api/internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/ihb.h"
#include "core/shooting.h"

#define GB_IHBJ_AUTO_N0 64        /* first N of the automatic growth */
#define GB_IHBJ_AUTO_NMAX 1024    /* its last */
#define GB_IHBJ_POINTS_MAX 20000  /* orbit samples */

typedef struct gb_ihbj {
	gb_model model;            /* parameters */
	long q;                    /* period q T */
	int shooting;              /* method: 0 ihb, 1 shooting */
	long harmonics;            /* N, 0: automatic */
	double truncation_tol;     /* for the automatic N */
	int winding_given;         /* winding set */
	long winding;              /* turns of beta per q T */
	double initial[3];         /* start of the guess's trajectory */
	long transient_periods;    /* before the guess is sampled */
	int guess_shooting;        /* guess: 0 trajectory, 1 shooting */
	double *coef;              /* 2 (2 coef_N + 1) given coefficients (x1, x2), or NULL */
	long coef_N;               /* their harmonics */
	double tol;                /* Newton tolerance */
	long max_points;           /* orbit samples */
	long hill_harmonics;       /* Hill matrix harmonics */
	gb_integrator integ;       /* for trajectories and the monodromy */
} gb_ihbj;

static const char *const gb_ihbj_keys[] = {
	"kind", "model", "q", "method", "harmonics", "truncation_tol", "winding", "initial",
	"transient_periods", "guess", "coefficients", "tol", "max_points", "hill_harmonics",
	"integrator", NULL
};
static const char *const gb_ihbj_methods[] = { "ihb", "shooting", NULL };
static const char *const gb_ihbj_guesses[] = { "trajectory", "shooting", NULL };

static const gb_integrator_rules gb_ihbj_rules = {
	.allow_error = 0, .default_error = 0, .default_method = &gb_stepper_dop853,
	.default_rtol = 1e-12, .estimate = 0,
};

/* "coefficients": {"x1": [odd count], "x2": [the same count]}. */
static int gb_ihbj_parse_coef(const json_t *root, gb_ihbj *j, gb_problem *p)
{
	static const char *const keys[] = { "x1", "x2", "x3", NULL };
	const json_t *obj, *a[2];
	size_t n, i;
	int c;

	if (gb_spec_object(root, "", "coefficients", &obj, p))
		return -1;
	if (obj == NULL)
		return 0;
	if (gb_field_check_keys(obj, "/coefficients", keys, p))
		return -1;
	for (c = 0; c < 2; c++) {
		a[c] = json_object_get(obj, c ? "x2" : "x1");
		if (!json_is_array(a[c]))
			return gb_problem_set(p, 422, "invalid-type", NULL,
					      c ? "/coefficients/x2" : "/coefficients/x1",
					      "an array of 2 N + 1 numbers [a0, a1, b1, ...] is needed");
	}
	n = json_array_size(a[0]);
	if (n % 2 == 0 || n > 2 * GB_IHB_N_MAX + 1)
		return gb_problem_set(p, 422, "out-of-range", NULL, "/coefficients/x1",
				      "%zu coefficients: need an odd count up to %d", n,
				      2 * GB_IHB_N_MAX + 1);
	if (json_array_size(a[1]) != n)
		return gb_problem_set(p, 422, "out-of-range", NULL, "/coefficients/x2",
				      "x2 needs as many coefficients as x1 (%zu)", n);
	j->coef_N = (long)(n - 1) / 2;
	j->coef = malloc(2 * n * sizeof *j->coef);
	if (j->coef == NULL)
		return gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
	for (c = 0; c < 2; c++)
		for (i = 0; i < n; i++) {
			char ptr[64];

			snprintf(ptr, sizeof ptr, "/coefficients/x%d/%zu", c + 1, i);
			if (gb_field_number(json_array_get(a[c], i), ptr, &j->coef[c * n + i], p))
				return -1;
		}
	return 0;
}

static int gb_ihbj_parse(const json_t *root, void *spec, gb_problem *p)
{
	gb_ihbj *j = spec;
	double T, w;
	int given;

	if (gb_field_check_keys(root, "", gb_ihbj_keys, p) || gb_spec_parse_model(root, &j->model, p))
		return -1;
	if (gb_spec_int_opt(root, "", "q", 1, 1, GB_SHOOTING_Q_MAX, &j->q, p) ||
	    gb_spec_enum_opt(root, "", "method", gb_ihbj_methods, 0, &j->shooting, p) ||
	    gb_spec_int_opt(root, "", "harmonics", 0, 0, GB_IHB_N_MAX, &j->harmonics, p) ||
	    gb_spec_enum_opt(root, "", "guess", gb_ihbj_guesses, 0, &j->guess_shooting, p) ||
	    gb_spec_int_opt(root, "", "transient_periods", 300, 0, 100000,
			    &j->transient_periods, p) ||
	    gb_spec_int_opt(root, "", "max_points", 512, 2, GB_IHBJ_POINTS_MAX, &j->max_points,
			    p) ||
	    gb_spec_int_opt(root, "", "hill_harmonics", GB_IHB_HILL_N_DEFAULT, 1,
			    GB_IHB_HILL_N_MAX, &j->hill_harmonics, p))
		return -1;
	if (gb_field_number_opt(root, "", "truncation_tol", 1e-6, &j->truncation_tol, NULL, p) ||
	    gb_field_number_opt(root, "", "tol", 1e-10, &j->tol, NULL, p) ||
	    gb_field_number_opt(root, "", "winding", 0, &w, &given, p))
		return -1;
	if (!(j->truncation_tol > 0 && j->truncation_tol <= 1))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/truncation_tol",
				      "truncation_tol = %.17g must be in (0, 1]", j->truncation_tol);
	if (!(j->tol >= 1e-14 && j->tol <= 1e-2))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/tol",
				      "tol = %.17g must be in [1e-14, 1e-2]", j->tol);
	if (given && (w != floor(w) || fabs(w) > 1000))
		return gb_problem_set(p, 422, "out-of-range", NULL, "/winding",
				      "winding must be a whole number of turns, |w| <= 1000");
	j->winding_given = given;
	j->winding = given ? (long)w : 0;
	if (j->harmonics == 0 && json_object_get(root, "harmonics") != NULL)
		return gb_problem_set(p, 422, "out-of-range", NULL, "/harmonics",
				      "harmonics must be at least 1 (omit it for automatic)");
	j->initial[0] = 1.0;
	j->initial[1] = 3.0;
	j->initial[2] = 0.0;
	if (gb_spec_parse_state(root, "initial", &j->model, j->initial, p) ||
	    gb_ihbj_parse_coef(root, j, p))
		return -1;
	if (j->coef != NULL && j->shooting)
		return gb_problem_set(p, 422, "invalid-combination", NULL, "/coefficients",
				      "coefficients are a guess for method ihb only");
	T = gb_model_period(&j->model);
	return gb_integrator_parse(root, &gb_ihbj_rules, T,
				   (double)(j->transient_periods + j->q) * T,
				   "/transient_periods", &j->integ, p);
}

static void gb_ihbj_canonical(const void *spec, gb_strbuf *b)
{
	const gb_ihbj *j = spec;
	long i, n = 2 * j->coef_N + 1;

	gb_strbuf_add(b, "{");
	if (j->coef != NULL) {
		int c;

		gb_strbuf_add(b, "\"coefficients\":{");
		for (c = 0; c < 2; c++) {
			gb_strbuf_add(b, c ? "],\"x2\":[" : "\"x1\":[");
			for (i = 0; i < n; i++) {
				if (i)
					gb_strbuf_add(b, ",");
				gb_strbuf_add_double(b, j->coef[c * n + i]);
			}
		}
		gb_strbuf_add(b, "]},");
	}
	gb_strbuf_add(b, "\"guess\":");
	gb_strbuf_add(b, j->guess_shooting ? "\"shooting\"" : "\"trajectory\"");
	gb_spec_canon_num(b, ",", "harmonics", (double)j->harmonics);
	gb_spec_canon_num(b, ",", "hill_harmonics", (double)j->hill_harmonics);
	gb_spec_canon_state(b, ",", "initial", j->initial);
	gb_strbuf_add(b, ",");
	gb_integrator_canonical(&j->integ, &gb_ihbj_rules, b);
	gb_strbuf_add(b, ",\"kind\":\"ihb\"");
	gb_spec_canon_num(b, ",", "max_points", (double)j->max_points);
	gb_strbuf_add(b, ",\"method\":");
	gb_strbuf_add(b, j->shooting ? "\"shooting\"" : "\"ihb\"");
	gb_strbuf_add(b, ",");
	gb_spec_canon_model(&j->model, b);
	gb_spec_canon_num(b, ",", "q", (double)j->q);
	gb_spec_canon_num(b, ",", "tol", j->tol);
	gb_spec_canon_num(b, ",", "transient_periods", (double)j->transient_periods);
	gb_spec_canon_num(b, ",", "truncation_tol", j->truncation_tol);
	if (j->winding_given)
		gb_spec_canon_num(b, ",", "winding", (double)j->winding);
	gb_strbuf_add(b, "}");
}

static void gb_ihbj_clear(void *spec)
{
	free(((gb_ihbj *)spec)->coef);
}

/* What the task found (either method). */
typedef struct gb_ihbj_out {
	gb_ihb_result ihb;         /* method ihb */
	gb_shooting_result sh;     /* method shooting, or the shooting guess */
	double *orbit;             /* 3 max_points samples over q T */
	int trials;                /* values of N tried (automatic) */
	unsigned long nfe;         /* RHS evaluations of every trajectory */
	double wall_s;             /* all of the task */
} gb_ihbj_out;

static void gb_ihbj_out_free(void *out)
{
	gb_ihbj_out *o = out;

	if (o == NULL)
		return;
	gb_ihb_result_clear(&o->ihb);
	gb_shooting_result_clear(&o->sh);
	free(o->orbit);
	free(o);
}

/* Shooting from the state after the transient. */
static gb_status gb_ihbj_shoot(const gb_ihbj *j, gb_ihbj_out *o, gb_error *err)
{
	gb_shooting_spec s;
	gb_status rc = GB_OK;

	memset(&s, 0, sizeof s);
	s.model = j->model;
	s.q = (int)j->q;
	memcpy(s.guess, j->initial, sizeof s.guess);
	if (j->transient_periods > 0) {
		double ends[6];

		rc = gb_shooting_orbit(&j->model, j->integ.method, &j->integ.ode, j->initial,
				       (int)j->transient_periods, 2, ends, err);
		memcpy(s.guess, ends + 3, sizeof s.guess);
	}
	if (rc != GB_OK)
		return rc;
	s.winding_given = j->winding_given;
	s.winding = j->winding;
	s.tol = j->tol;
	s.max_iter = 50;
	s.method = j->integ.method;
	s.ode = j->integ.ode;
	rc = gb_shooting_run(&s, NULL, NULL, &o->sh, err);
	o->nfe += o->sh.stats.nfe;
	return rc;
}

/* The ihb method: the guess, then one N or the automatic growth. */
static gb_status gb_ihbj_ihb(const gb_ihbj *j, gb_progress_fn progress, void *ctx,
			     gb_ihbj_out *o, gb_error *err)
{
	int N = j->harmonics ? (int)j->harmonics : GB_IHBJ_AUTO_N0, gN;
	double *g = NULL;
	long w = j->winding;
	gb_ode_stats st = {0};
	gb_ihb_spec s;
	gb_status rc = GB_OK;

	gN = j->coef != NULL ? (int)j->coef_N : N;
	if (j->coef != NULL) {
		g = malloc(2 * (size_t)(2 * gN + 1) * sizeof *g);
		if (g != NULL)
			memcpy(g, j->coef, 2 * (size_t)(2 * gN + 1) * sizeof *g);
	} else {
		double x0[3];
		long tp = j->transient_periods;

		memcpy(x0, j->initial, sizeof x0);
		if (j->guess_shooting) {
			rc = gb_ihbj_shoot(j, o, err);
			if (rc != GB_OK)
				return rc;
			memcpy(x0, o->sh.section, sizeof x0);
			tp = 0;
		}
		g = malloc(2 * (size_t)(2 * gN + 1) * sizeof *g);
		if (g != NULL)
			rc = gb_ihb_guess_trajectory(&j->model, x0, tp, (int)j->q, gN, j->integ.method,
						     &j->integ.ode, g, &w, &st, err);
		o->nfe += st.nfe;
		if (j->winding_given)
			w = j->winding;
	}
	if (g == NULL)
		return gb_error_set(err, GB_ENOMEM, "", "out of memory");
	if (rc != GB_OK)
		goto out;
	memset(&s, 0, sizeof s);
	s.model = j->model;
	s.q = (int)j->q;
	s.winding = w;
	s.tol = j->tol;
	s.max_iter = 60;
	s.hill_N = (int)j->hill_harmonics;
	s.method = j->integ.method;
	s.ode = j->integ.ode;
	for (;;) {
		double *next;

		/* The estimates by halving and the stability only for the last N. */
		s.halving = s.no_stability = j->harmonics == 0 && N < GB_IHBJ_AUTO_NMAX;
		if (j->harmonics)
			s.halving = 1;
		s.N = N;
		s.guess = g;
		s.guess_N = gN;
		gb_ihb_result_clear(&o->ihb);
		rc = gb_ihb_run(&s, progress, ctx, &o->ihb, err);
		o->trials++;
		o->nfe += o->ihb.stats.nfe;
		if (rc != GB_OK || j->harmonics || N >= GB_IHBJ_AUTO_NMAX)
			break;
		if (o->ihb.tail <= j->truncation_tol && !s.no_stability)
			break;
		if (o->ihb.tail <= j->truncation_tol) {
			/* Found: solve once more at this N with the estimates and stability,
			 * from the solution itself (one residual evaluation). */
			next = realloc(g, 2 * (size_t)(2 * N + 1) * sizeof *g);
			if (next == NULL) {
				rc = gb_error_set(err, GB_ENOMEM, "", "out of memory");
				break;
			}
			g = next;
			memcpy(g, o->ihb.coef, 2 * (size_t)(2 * N + 1) * sizeof *g);
			gN = N;
			s.N = N;
			s.guess = g;
			s.guess_N = gN;
			s.halving = 1;
			s.no_stability = 0;
			gb_ihb_result_clear(&o->ihb);
			rc = gb_ihb_run(&s, progress, ctx, &o->ihb, err);
			o->nfe += o->ihb.stats.nfe;
			break;
		}
		/* Grow by 3/2 (even), starting from this solution. */
		next = realloc(g, 2 * (size_t)(2 * N + 1) * sizeof *g);
		if (next == NULL) {
			rc = gb_error_set(err, GB_ENOMEM, "", "out of memory");
			break;
		}
		g = next;
		memcpy(g, o->ihb.coef, 2 * (size_t)(2 * N + 1) * sizeof *g);
		gN = N;
		N = (3 * N / 2 + 1) / 2 * 2;
		if (N > GB_IHBJ_AUTO_NMAX)
			N = GB_IHBJ_AUTO_NMAX;
	}
	if (rc == GB_OK && !j->harmonics && !(o->ihb.tail <= j->truncation_tol))
		rc = gb_error_set(err, GB_ENOCONV, "truncation_tol", "the truncation estimate "
				  "%.3g at N = %d is above truncation_tol = %.3g", o->ihb.tail, N,
				  j->truncation_tol);
out:
	free(g);
	return rc;
}

static gb_status gb_ihbj_task(const void *spec, size_t i, gb_progress_fn progress, void *ctx,
			      void **out, gb_problem *p)
{
	const gb_ihbj *j = spec;
	gb_ihbj_out *o = calloc(1, sizeof *o);
	gb_error err = {0};
	gb_status rc;
	long k;

	(void)i;
	*out = NULL;
	if (o == NULL) {
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		return GB_ENOMEM;
	}
	rc = j->shooting ? gb_ihbj_shoot(j, o, &err) : gb_ihbj_ihb(j, progress, ctx, o, &err);
	if (rc == GB_OK) {
		o->orbit = malloc(3 * (size_t)j->max_points * sizeof *o->orbit);
		if (o->orbit == NULL)
			rc = gb_error_set(&err, GB_ENOMEM, "", "out of memory");
	}
	if (rc == GB_OK && j->shooting) {
		rc = gb_shooting_orbit(&j->model, j->integ.method, &j->integ.ode, o->sh.section,
				       (int)j->q, (int)j->max_points, o->orbit, &err);
		o->wall_s = o->sh.wall_s;
	} else if (rc == GB_OK) {
		double h = (double)j->q * gb_model_period(&j->model) / (double)(j->max_points - 1);

		for (k = 0; k < j->max_points; k++)
			gb_ihb_eval(&o->ihb, (double)k * h, o->orbit + 3 * k);
		o->wall_s = o->ihb.wall_s + o->sh.wall_s;
	}
	if (rc != GB_OK) {
		gb_ihbj_out_free(o);
		return gb_core_failed(rc, &err, p);
	}
	*out = o;
	return GB_OK;
}

static double gb_ihbj_wrap(double b)
{
	double w = remainder(b, 2 * M_PI);

	return w == -M_PI ? M_PI : w;
}

/* An array of the three [re, im] multipliers. */
static gb_status gb_ihbj_mult(json_t *doc, const char *key, const double m[3][2],
			      gb_problem *p)
{
	json_t *a = json_array();
	char base[48];
	gb_status rc = GB_OK;
	int k;

	snprintf(base, sizeof base, "/%s", key);
	for (k = 0; a != NULL && rc == GB_OK && k < 3; k++) {
		json_t *e = NULL;

		rc = gb_enc_reals(m[k], 2, base, &e, p);
		if (rc == GB_OK && json_array_append_new(a, e) != 0)
			rc = GB_ENOMEM;
	}
	if (a == NULL || rc == GB_ENOMEM) {
		json_decref(a);
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		return GB_ENOMEM;
	}
	if (rc != GB_OK) {
		json_decref(a);
		return rc;
	}
	return gb_enc_set_new(doc, "", key, a, p);
}

/* A value that may be infinite or absent (< 0) as null. */
static gb_status gb_ihbj_opt_real(json_t *obj, const char *base, const char *key, double v,
				  gb_problem *p)
{
	if (!isfinite(v) || v < 0)
		return gb_enc_set_new(obj, base, key, json_null(), p);
	return gb_enc_set_real(obj, base, key, v, p);
}

static gb_status gb_ihbj_enc_coef(json_t *doc, const gb_ihb_result *r, gb_problem *p)
{
	json_t *c = json_object(), *a = NULL;
	size_t L = 2 * (size_t)r->N + 1;
	gb_status rc = gb_enc_set_new(doc, "", "coefficients", c, p);
	int k;

	for (k = 0; rc == GB_OK && k < 3; k++) {
		char key[4], base[32];

		snprintf(key, sizeof key, "x%d", k + 1);
		snprintf(base, sizeof base, "/coefficients/%s", key);
		rc = gb_enc_reals(r->coef + k * L, L, base, &a, p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(c, "/coefficients", key, a, p);
	}
	return rc;
}

static gb_status gb_ihbj_reduce(const void *spec, void *const *outs, size_t n, char **result,
				size_t *len, gb_problem *p)
{
	const gb_ihbj *j = spec;
	const gb_ihbj_out *o = outs[0];
	const gb_ihb_result *r = &o->ihb;
	const gb_shooting_result *s = &o->sh;
	json_t *doc = json_object(), *acc = json_object(), *cost = json_object(), *a = NULL;
	double sec[3 * GB_SHOOTING_Q_MAX];
	const double *src = j->shooting ? s->section : r->section;
	gb_status rc;
	long k;

	(void)n;
	rc = gb_enc_set_new(doc, "", "kind", json_string("ihb"), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "accuracy", acc, p);
	else
		json_decref(acc);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "cost", cost, p);
	else
		json_decref(cost);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "method", json_string(j->shooting ? "shooting" : "ihb"),
				    p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "q", json_integer(j->q), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "winding",
				    json_integer(j->shooting ? s->winding : r->winding), p);
	for (k = 0; k < 3 * j->q; k++)
		sec[k] = k % 3 == 1 ? gb_ihbj_wrap(src[k]) : src[k];
	if (rc == GB_OK)
		rc = gb_enc_rows3(sec, (size_t)j->q, "/section", &a, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "section", a, p);
	if (rc == GB_OK)
		rc = gb_enc_rows3(o->orbit, (size_t)j->max_points, "/orbit/x", &a, p);
	if (rc == GB_OK) {
		json_t *orb = json_object();

		rc = gb_enc_set_new(doc, "", "orbit", orb, p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(orb, "/orbit", "x", a, p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(orb, "/orbit", "tau_end",
					     (double)j->q * gb_model_period(&j->model), p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(orb, "/orbit", "points", json_integer(j->max_points), p);
	}
	if (rc == GB_OK)
		rc = gb_enc_set_real(doc, "", "residual", j->shooting ? s->residual : r->residual, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "iterations",
				    json_integer(j->shooting ? s->iterations : r->iterations), p);
	if (rc == GB_OK)
		rc = gb_ihbj_mult(doc, "floquet_multipliers", j->shooting ? s->mult : r->mult, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "stable",
				    json_boolean(j->shooting ? s->stable : r->stable), p);
	if (rc == GB_OK && !j->shooting) {
		rc = gb_ihbj_enc_coef(doc, r, p);
		if (rc == GB_OK)
			rc = gb_ihbj_mult(doc, "hill", r->hill, p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(doc, "", "hill_stable", json_boolean(r->hill_stable), p);
		if (rc == GB_OK)
			rc = gb_ihbj_opt_real(doc, "", "truncation_error", r->tail, p);
		if (rc == GB_OK)
			rc = gb_ihbj_opt_real(doc, "", "truncation_error_halving", r->halving, p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(acc, "/accuracy", "harmonics", json_integer(r->N), p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(acc, "/accuracy", "samples", json_integer(r->M), p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(acc, "/accuracy", "hill_harmonics",
					    json_integer(r->hill_N), p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(acc, "/accuracy", "truncation_tol", j->truncation_tol, p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(acc, "/accuracy", "harmonics_chosen",
					    json_string(j->harmonics ? "given" : "automatic"), p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(acc, "/accuracy", "truncation_error_kind", json_string(
				"time-domain max-norm: content of the last eighth of the harmonics "
				"plus its geometric continuation (tail; null when they do not decay), "
				"and the distance to the N / 2 solution (halving; an upper bound)"), p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(acc, "/accuracy", "coefficient_layout", json_string(
				"[a0, a1, b1, ..., aN, bN] of u(tau) = a0 + sum a_j cos(j w0 tau) + b_j "
				"sin(j w0 tau), w0 = eta / q; x2 = winding w0 tau + u2; x3 = x2'"), p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(cost, "/cost", "solve_s", r->wall_solve_s, p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(cost, "/cost", "hill_s", r->wall_hill_s, p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(cost, "/cost", "samples", json_integer((json_int_t)r->samples),
					    p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(cost, "/cost", "iterations_total",
					    json_integer(r->iterations_total), p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(cost, "/cost", "harmonics_tried", json_integer(o->trials), p);
	}
	if (rc == GB_OK)
		rc = gb_enc_set_new(acc, "/accuracy", "method",
				    json_string(j->shooting ? "shooting" : "ihb"), p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(acc, "/accuracy", "tol", j->tol, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(acc, "/accuracy", "tol_kind", json_string(
			j->shooting ? "max-norm of the Newton step on the section"
				    : "2-norm of the projected residual (the corrective vector)"), p);
	if (rc == GB_OK) {
		json_t *in = json_object();

		rc = gb_enc_set_new(acc, "/accuracy", "integrator", in, p);
		if (rc == GB_OK)
			rc = gb_integrator_encode(in, "/accuracy/integrator", &j->integ, p);
	}
	if (rc == GB_OK)
		rc = gb_enc_set_real(cost, "/cost", "wall_s", o->wall_s, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(cost, "/cost", "rhs_evals", json_integer((json_int_t)o->nfe), p);
	if (rc == GB_OK && j->shooting)
		rc = gb_enc_set_new(cost, "/cost", "iterations", json_integer(s->iterations), p);
	if (rc == GB_OK)
		rc = gb_enc_dump(doc, result, len, p);
	json_decref(doc);
	return rc;
}

const gb_kind gb_kind_ihb = {
	.name = "ihb",
	.spec_size = sizeof(gb_ihbj),
	.parse = gb_ihbj_parse,
	.canonical = gb_ihbj_canonical,
	.clear = gb_ihbj_clear,
	.ntasks = NULL,
	.run_task = gb_ihbj_task,
	.free_task = gb_ihbj_out_free,
	.reduce = gb_ihbj_reduce,
};
