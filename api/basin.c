/*
 * basin.c: the basin job. The basins of attraction of the stroboscopic map (at the section
 * tau = phase T) on a grid of (x1, beta, beta_dot) by the basin core (core/basin.h: MICM,
 * lazy MICM or direct integration of every cell), every attractor found and verified
 * there, then the fractal measures of the label array (core/fractal.h) and a cross-check
 * of the labels against true integration of a sample of cells.
 *
 * Its fields: gb_basin_rows below (`gimbal fields basin`). What the core does not support
 * yet is refused: an integrator other than dop853 with rtol/atol (the core's batched
 * stepper), hmax. Given attractors ("attractors") are verified at parse time
 * (shooting, a few ms each, with the job's torque, at the job's section phase), so a
 * list that holds something other than stable periodic orbits of this section is
 * refused at once.
 *
 * phase: the section at tau0 = phase T (default 0); the core starts every integration
 * there (core/basin.h). model.torque: the map is that of the torqued system over one T
 * from tau0 (the core restarts every settling round there), so the torque must repeat with
 * T from tau0 on: t_on <= tau0, and a constant, a periodic one with omega T / (2 pi) whole
 * (omega = k eta) or a square wave with frequency T whole; anything else is 422 with the
 * reason at its field (gb_shooting_torque_fits). It acts in every integration of the job
 * (the batched lanes, the shooting of candidates, the sample check).
 *
 * Tasks. The core's work is phases: image tasks (parallel), the interpolated map
 * (sequential), rounds of settle tasks (parallel) each ended by a reduce (sequential),
 * then the result, the sample check and the fractal measures (sequential). A gb_kind's
 * tasks are flat, so the job has GB_BSN_TASKS "crew" tasks that share one gb_basin (a
 * crew in the parsed spec, behind a mutex): each crew task takes the next core task of
 * the current parallel phase; the task that finishes the last one of a phase runs the
 * sequential step that follows, while the others wait (polling their progress function
 * every 20 ms, so a cancel reaches them too). A crew task only waits for work that a
 * running crew task is doing, so one worker running the tasks in order (gb_job_run: task
 * 0 does everything, the others find the job done) and any number of workers finish.
 * The core's labels do not depend on which thread ran which core task (basin.h), so the
 * result is the same for any number of workers (tests/api/test_basin.c). The first
 * failure (a cancel, out of memory) is kept and every crew task returns it. The reduce
 * encodes the crew's result and resets the crew (a job run again computes again).
 * Progress: each crew task reports the whole job's fraction (phase weights and
 * gb_bsn_progress below), the largest so far, and the kind says so (shared_progress), so
 * the scheduler takes the largest report rather than the mean over the crew tasks (which
 * lagged at 1/4 on one worker and jumped at the end).
 *
 * Units (`gimbal run --mpi`, below): a micm job's node images in slabs that other
 * processes compute, loaded by the reduce of the units in place of the image tasks,
 * which then runs the crew as the daemon's workers do.
 *
 * Labels: one byte a cell, 0 unknown (no attractor: an unstable orbit on a node, a
 * failure), k the attractor of id k (ids from 1; the core keeps at most 250), in the
 * core's order (x1 slowest, beta_dot fastest), deflated by zlib (compress2, level 6) and
 * base64 (RFC 4648, padded).
 *
 * Fraction uncertainty: the share of the grid's cells that carry the attractor's label
 * and have a face neighbour (+-1 along an axis of more than one cell, beta not wrapped)
 * of another label: the cells whose label a finer grid may change (the resolution
 * bound; the labels off the boundary are checked by the sample). The largest exponent of
 * a periodic attractor is log(mult_max) / (period T) from the core's multipliers; a
 * recurrent set has none here (omitted).
 *
 * Sample check: check_cells cells picked by a fixed LCG (the same cells for the same
 * grid; every cell once when check_cells >= the cells), each classified by
 * gb_basin_classify_state (true integration from the cell's state against the attractors
 * found, no new one, up to max_periods), sequentially in the crew's last step; the
 * agreement is stated over all of them and over those off the boundary (no face
 * neighbour of another label). Cost: about 1 ms a cell at gamma 2.9 (0.7-0.9 s for the
 * default 1000 on a loaded machine).
 */
#include "api/desc.h"

#include <math.h>
#include <pthread.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <zlib.h>

#include "core/basin.h"
#include "core/fractal.h"
#include "core/shooting.h"

#define GB_BSN_TASKS 4                /* crew tasks of a job */
#define GB_BSN_SMALL 4096             /* cells: one crew task below */
#define GB_BSN_CELLS_MAX 32000000L    /* cells of one job (303^3 = 27.8e6) */
#define GB_BSN_MEM_MAX 2.0e9          /* bytes of one job's arrays (estimate) */
#define GB_BSN_COUNT_MAX 4001         /* points of one axis */
#define GB_BSN_STAGE_TASK_CELLS 512   /* cells of a settle task of a staged reduce */

enum { GB_BSN_AUTO = 0, GB_BSN_MICM, GB_BSN_DIRECT, GB_BSN_LAZY };
static const char *const gb_bsn_methods[] = { "auto", "micm", "direct", "lazy", NULL };

/* Crew phases. */
enum { GB_CREW_NEW = 0, GB_CREW_IMAGES, GB_CREW_SETTLE, GB_CREW_SEQ, GB_CREW_DONE,
       GB_CREW_FAILED };

/* A settle task recorded by an earlier attempt (gb_bsn_preload_rounds). */
typedef struct gb_bsn_row {
	size_t round, k;            /* its settling round (from 0) and task */
	unsigned char *bytes;       /* its bytes (malloc'd; NULL once loaded or refused) */
	size_t len;
} gb_bsn_row;

/* What the sample check found. */
typedef struct gb_bsn_check {
	long cells, agree;          /* sampled, agreeing with the map */
	long inner, inner_agree;    /* of them off the boundary */
	double wall_s;
} gb_bsn_check;

typedef struct gb_bsn_crew {
	pthread_mutex_t mu;
	pthread_cond_t cv;
	int phase;                  /* GB_CREW_* */
	int active;                 /* crew tasks inside */
	gb_basin *b;
	size_t ntask, next, done;   /* the current parallel phase */
	double lo, width;           /* its share of the job's progress */
	double frac;                /* the job's fraction so far (the largest reported) */
	double part[GB_BSN_TASKS];  /* each crew task's core task in flight: its fraction */
	gb_status fail;             /* GB_CREW_FAILED: the first failure ... */
	gb_problem prob;            /* ... and its problem */
	gb_basin_result res;        /* GB_CREW_DONE */
	int have_fractal;
	gb_fractal_result fr;
	gb_bsn_check chk;
	double t0, wall_s;
	double t_mark;              /* start of the current phase */
	double wall_img, wall_map, wall_settle; /* wall time of the phases */
	gb_wire_rd *pre;            /* gb_bsn_reduce_units: the node images in slabs, loaded
				     * instead of computed (NULL: computed) */
	size_t npre;                /* slabs */
	int staged;                 /* gb_bsn_stage_*: the step stops after the settling
				     * (GB_CREW_SEQ, no tasks) and the caller runs the rounds */
	int slabs;                  /* GB_CREW_IMAGES is over the job's units (slabs), each
				     * reported to the sink (gb_report_unit) for the record */
	unsigned char **kept;       /* [nunits] slabs recorded by an earlier attempt
				     * (gb_bsn_preload_units: payloads, malloc'd; NULL where
				     * none), loaded in place of computing them */
	size_t *keptlen, nkept;
	size_t round;               /* the settling round in progress (from 0) */
	gb_bsn_row *rows;           /* [nrows] settle tasks recorded by an earlier attempt,
				     * by round and task (gb_bsn_preload_rounds): each round's
				     * loaded as it begins, in place of running them */
	size_t nrows;
	unsigned char *loaded;      /* [ntask] of the round in progress: 1 for a task loaded
				     * from rows, not handed out (NULL: none) */
} gb_bsn_crew;

typedef struct gb_bsn_job {
	gb_model model;
	gb_torque torque;           /* model.torque (GB_TORQUE_NONE: none), T-periodic */
	gb_basin_axis axis[3];      /* x1, beta, beta_dot */
	int method;                 /* GB_BSN_*, resolved (never auto after parse) */
	gb_integrator integ;
	double capture;
	long max_periods;
	long check_cells;
	double phase;               /* section phase tau0 / T, in [0, 1) */
	double image_rtol;          /* rtol of the node images (core: spec.image_rtol) */
	int ngiven;                 /* attractors given */
	gb_basin_attractor given[GB_BASIN_GIVEN_MAX]; /* verified (points refined, malloc'd) */
	double *given_raw[GB_BASIN_GIVEN_MAX]; /* the points as given (the canonical text) */
	gb_bsn_crew *crew;          /* shared by the crew tasks (made by parse) */
} gb_bsn_job;

#define BSN(m) offsetof(gb_bsn_job, m)

static const char *const gb_bsn_axis_names[3] = { "x1", "beta", "beta_dot" };

/* ---- spec --------------------------------------------------------------------------- */

static double gb_bsn_horizon(const gb_fctx *c)
{
	const gb_bsn_job *j = c->spec;

	return (double)(j->max_periods > 0 ? j->max_periods : 400) * c->T;
}

static const gb_integrator_rules gb_bsn_rules = {
	.allow_error = 0, .default_error = 0, .default_method = &gb_stepper_dop853,
	.default_rtol = 1e-8, .estimate = 0, .horizon = gb_bsn_horizon,
	.horizon_ptr = "/max_periods",
};

/* One axis: a number (a fixed value) or {from, to, count} (count >= 2, from < to). */
static int gb_fc_axis_parse(const json_t *obj, const char *base, const gb_fdesc *f,
			    gb_fctx *c, gb_problem *p)
{
	gb_basin_axis *a = GB_FD_AT(c->spec, f->off, gb_basin_axis);
	const gb_basin_axis *d = f->arg;
	const json_t *v = json_object_get(obj, f->name);
	static const char *const keys[] = { "from", "to", "count", NULL };
	char ptr[128], q[160];
	const json_t *cnt;
	double x;

	gb_pointer_join(ptr, sizeof ptr, base, f->name);
	*a = *d;
	if (v == NULL)
		return 0;
	if (json_is_number(v)) {
		if (gb_field_number(v, ptr, &x, p))
			return -1;
		*a = (gb_basin_axis){ x, x, 1 };
		return 0;
	}
	if (!json_is_object(v))
		return gb_problem_set(p, 422, "invalid-type", NULL, ptr, "%s must be a number "
				      "(a fixed value) or {from, to, count}, not %s", ptr,
				      gb_json_type_name(v));
	if (gb_field_check_keys(v, ptr, keys, p))
		return -1;
	snprintf(q, sizeof q, "%s/from", ptr);
	if (json_object_get(v, "from") == NULL)
		return gb_problem_set(p, 422, "missing-field", NULL, q, "%s is required", q);
	if (gb_field_number(json_object_get(v, "from"), q, &a->from, p))
		return -1;
	snprintf(q, sizeof q, "%s/to", ptr);
	if (json_object_get(v, "to") == NULL)
		return gb_problem_set(p, 422, "missing-field", NULL, q, "%s is required", q);
	if (gb_field_number(json_object_get(v, "to"), q, &a->to, p))
		return -1;
	if (!(a->to > a->from))
		return gb_problem_set(p, 422, "out-of-range", NULL, q, "%s must be greater "
				      "than from (%.17g), not %.17g", q, a->from, a->to);
	snprintf(q, sizeof q, "%s/count", ptr);
	cnt = json_object_get(v, "count");
	if (cnt == NULL)
		return gb_problem_set(p, 422, "missing-field", NULL, q, "%s is required", q);
	if (gb_field_number(cnt, q, &x, p))
		return -1;
	if (x != floor(x) || x < 2 || x > GB_BSN_COUNT_MAX)
		return gb_problem_set(p, 422, "out-of-range", NULL, q, "%s must be an integer "
				      "from 2 to %d, not %.17g (one point: give the value)", q,
				      GB_BSN_COUNT_MAX, x);
	a->count = (long)x;
	return 0;
}

static int gb_fc_axis_canonical(const gb_fdesc *f, const void *spec, gb_strbuf *b)
{
	const gb_basin_axis *a = GB_FD_AT(spec, f->off, const gb_basin_axis);
	char num[32];

	if (a->count == 1) {
		gb_strbuf_add_double(b, a->from);
		return 1;
	}
	snprintf(num, sizeof num, "%ld", a->count);
	gb_strbuf_add(b, "{\"count\":");
	gb_strbuf_add(b, num);
	gb_strbuf_add(b, ",\"from\":");
	gb_strbuf_add_double(b, a->from);
	gb_strbuf_add(b, ",\"to\":");
	gb_strbuf_add_double(b, a->to);
	gb_strbuf_add(b, "}");
	return 1;
}

static json_t *gb_fc_axis_schema(const gb_fdesc *f)
{
	const gb_basin_axis *d = f->arg;
	json_t *dflt = d->count == 1 ? json_real(d->from)
		: json_pack("{s:f,s:f,s:I}", "from", d->from, "to", d->to, "count",
			    (json_int_t)d->count);
	json_t *cnt = json_pack("{s:s,s:i,s:i}", "type", "integer", "minimum", 2, "maximum",
				GB_BSN_COUNT_MAX);
	json_t *props = json_pack("{s:{s:s},s:{s:s},s:o}", "from", "type", "number", "to",
				  "type", "number", "count", cnt);
	json_t *range = json_pack("{s:s,s:b,s:[s,s,s],s:o}", "type", "object",
				  "additionalProperties", 0, "required", "from", "to", "count",
				  "properties", props);

	return json_pack("{s:[{s:s},o],s:o}", "oneOf", "type", "number", range, "default",
			 dflt);
}

static const gb_fcustom gb_fc_axis = { gb_fc_axis_parse, gb_fc_axis_canonical,
				       gb_fc_axis_schema };

static const gb_basin_axis gb_bsn_dflt_axis[3] = {
	{ 0, 0, 1 }, { -M_PI, M_PI, 41 }, { -3, 3, 41 }
};

/* The cells and the memory of the grid (after beta_dot). */
static int gb_bsn_check_grid(gb_fctx *c, const gb_fdesc *f, const char *ptr, gb_problem *p)
{
	const gb_bsn_job *j = c->spec;
	double cells = (double)j->axis[0].count * (double)j->axis[1].count *
		       (double)j->axis[2].count;
	/* node images 24, labels 2 + 1 + 2 (the fractal's copy), compressed text ~1 */
	double mem = cells * (24.0 + 6.0);

	if (cells > (double)GB_BSN_CELLS_MAX)
		return gb_problem_set(p, 422, "out-of-range", NULL, "/grid", "the grid has %.0f "
				      "cells (%ld x %ld x %ld), more than the %ld one job may "
				      "map", cells, j->axis[0].count, j->axis[1].count,
				      j->axis[2].count, GB_BSN_CELLS_MAX);
	if (mem > GB_BSN_MEM_MAX)
		return gb_problem_set(p, 422, "out-of-range", NULL, "/grid", "the grid needs "
				      "about %.3g bytes, more than the %.3g one job may use", mem,
				      GB_BSN_MEM_MAX);
	/* at least one map (one T from tau = 0) per cell */
	return gb_torque_check_work(&j->torque, c->T, cells, "one map of each cell", p);
}

/* auto: micm for a 3-D grid, lazy for a section scene (an axis fixed). */
static int gb_bsn_check_method(gb_fctx *c, const gb_fdesc *f, const char *ptr,
			       gb_problem *p)
{
	gb_bsn_job *j = c->spec;

	if (j->method == GB_BSN_AUTO)
		j->method = (j->axis[0].count > 1 && j->axis[1].count > 1 &&
			     j->axis[2].count > 1) ? GB_BSN_MICM : GB_BSN_LAZY;
	return 0;
}

/* The core integrates with the batched dop853 (rtol, atol) only. */
static int gb_bsn_check_integ(gb_fctx *c, const gb_fdesc *f, const char *ptr,
			      gb_problem *p)
{
	const gb_bsn_job *j = c->spec;

	if (j->integ.method != &gb_stepper_dop853)
		return gb_problem_set(p, 422, "out-of-range", NULL, "/integrator/method",
				      "basin jobs integrate with dop853 (the batched stepper), "
				      "not %s (a tolerance without a method means dopri5: give "
				      "\"method\": \"dop853\" with it)", j->integ.method->name);
	if (j->integ.has_hmax || j->integ.ode.hmax != 0)
		return gb_problem_set(p, 422, "out-of-range", NULL, "/integrator/hmax",
				      "basin jobs take no hmax (the batched stepper has none)");
	return 0;
}

/*
 * "attractors": [{"points": [[x1, beta, beta_dot], ...]}, ...], each a periodic orbit of
 * the model in map order, verified here on the true map (gb_basin_given_verify: the job is
 * refused with 422 at /attractors/k/points when element k is not an attractor). {"from_job":
 * id} was replaced by api/job.c with the earlier basin job's periodic attractors. After
 * "model" in the rows (the model is read first).
 */
static int gb_fc_given_parse(const json_t *obj, const char *base, const gb_fdesc *f,
			     gb_fctx *c, gb_problem *p)
{
	gb_bsn_job *j = c->spec;
	const json_t *v = json_object_get(obj, f->name);
	static const char *const keys[] = { "points", NULL };
	char ptr[128], q[192];
	size_t k, i;
	int a;

	gb_pointer_join(ptr, sizeof ptr, base, f->name);
	if (v == NULL)
		return 0;
	if (!json_is_array(v) || json_array_size(v) < 1 ||
	    json_array_size(v) > GB_BASIN_GIVEN_MAX)
		return gb_problem_set(p, 422, json_is_array(v) ? "out-of-range" : "invalid-type",
				      NULL, ptr, "%s must be an array of 1 to %d attractors "
				      "{\"points\": [[x1, beta, beta_dot], ...]} (or {\"from_job\": "
				      "id})", ptr, GB_BASIN_GIVEN_MAX);
	for (k = 0; k < json_array_size(v); k++) {
		const json_t *e = json_array_get(v, k), *pts;
		gb_error err = {0};
		double *x;
		size_t np;

		snprintf(q, sizeof q, "%s/%zu", ptr, k);
		if (!json_is_object(e))
			return gb_problem_set(p, 422, "invalid-type", NULL, q, "%s must be an "
					      "object {\"points\": [...]}", q);
		if (gb_field_check_keys(e, q, keys, p))
			return -1;
		snprintf(q, sizeof q, "%s/%zu/points", ptr, k);
		pts = json_object_get(e, "points");
		np = json_array_size(pts);
		if (!json_is_array(pts) || np < 1 || np > GB_BASIN_GIVEN_PERIOD)
			return gb_problem_set(p, 422, pts == NULL ? "missing-field" :
					      "out-of-range", NULL, q, "%s must be an array of 1 "
					      "to %d states [x1, beta, beta_dot] (one cycle of the "
					      "orbit, in map order)", q, GB_BASIN_GIVEN_PERIOD);
		x = malloc(3 * np * sizeof *x);
		if (x == NULL)
			return gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		j->given_raw[j->ngiven] = x;
		for (i = 0; i < np; i++) {
			const json_t *r = json_array_get(pts, i);
			char rp[224];

			snprintf(rp, sizeof rp, "%s/%zu", q, i);
			if (!json_is_array(r) || json_array_size(r) != 3)
				return gb_problem_set(p, 422, "invalid-type", NULL, rp, "%s must "
						      "be a state [x1, beta, beta_dot]", rp);
			for (a = 0; a < 3; a++) {
				char ap[240];

				snprintf(ap, sizeof ap, "%s/%d", rp, a);
				if (gb_field_number(json_array_get(r, (size_t)a), ap, &x[3 * i + a],
						    p))
					return -1;
			}
		}
		j->given[j->ngiven].npoints = (long)np;  /* the raw count, for canonical */
		if (gb_basin_given_verify(&j->model, &j->torque, j->phase, x, (int)np,
					  &j->given[j->ngiven], &err) != GB_OK) {
			j->given[j->ngiven].points = NULL;
			if (err.code == GB_ENOMEM)
				return gb_problem_set(p, 500, "out-of-memory", NULL, "",
						      "out of memory");
			return gb_problem_set(p, 422, "out-of-range", NULL, q, "attractor %zu "
					      "(%s): %s", k, q, err.msg);
		}
		j->ngiven++;
	}
	return 0;
}

static int gb_fc_given_canonical(const gb_fdesc *f, const void *spec, gb_strbuf *b)
{
	const gb_bsn_job *j = spec;
	int k, a;
	long i;

	if (j->ngiven == 0)
		return 0;
	gb_strbuf_add(b, "[");
	for (k = 0; k < j->ngiven; k++) {
		gb_strbuf_add(b, k ? ",{\"points\":[" : "{\"points\":[");
		for (i = 0; i < j->given[k].npoints; i++) {
			gb_strbuf_add(b, i ? ",[" : "[");
			for (a = 0; a < 3; a++) {
				if (a)
					gb_strbuf_add(b, ",");
				gb_strbuf_add_double(b, j->given_raw[k][3 * i + a]);
			}
			gb_strbuf_add(b, "]");
		}
		gb_strbuf_add(b, "]}");
	}
	gb_strbuf_add(b, "]");
	return 1;
}

static json_t *gb_fc_given_schema(const gb_fdesc *f)
{
	json_t *state = json_pack("{s:s,s:{s:s},s:i,s:i}", "type", "array", "items", "type",
				  "number", "minItems", 3, "maxItems", 3);
	json_t *pts = json_pack("{s:s,s:o,s:i,s:i}", "type", "array", "items", state,
				"minItems", 1, "maxItems", GB_BASIN_GIVEN_PERIOD);
	json_t *one = json_pack("{s:s,s:b,s:[s],s:{s:o}}", "type", "object",
				"additionalProperties", 0, "required", "points", "properties",
				"points", pts);
	json_t *list = json_pack("{s:s,s:o,s:i,s:i}", "type", "array", "items", one,
				 "minItems", 1, "maxItems", GB_BASIN_GIVEN_MAX);
	json_t *from = json_pack("{s:s,s:b,s:[s],s:{s:{s:s,s:s}}}", "type", "object",
				 "additionalProperties", 0, "required", "from_job",
				 "properties", "from_job", "type", "string", "pattern",
				 "^[0-9a-f]{64}$");

	return json_pack("{s:[o,o],s:{s:b}}", "oneOf", list, from, "x-gimbal-form",
			 "hidden", 1);
}

static const gb_fcustom gb_fc_given = { gb_fc_given_parse, gb_fc_given_canonical,
					gb_fc_given_schema };

static const gb_fdesc gb_bsn_grid_rows[] = {
	{ .name = "x1", .type = GB_F_CUSTOM, .off = BSN(axis[0]), .custom = &gb_fc_axis,
	  .arg = &gb_bsn_dflt_axis[0], .doc = "x1 (rad): a fixed value or {from, to, count} "
	  "(count evenly spaced values, both ends included)." },
	{ .name = "beta", .type = GB_F_CUSTOM, .off = BSN(axis[1]), .custom = &gb_fc_axis,
	  .arg = &gb_bsn_dflt_axis[1], .doc = "beta (rad): a fixed value or {from, to, count}; "
	  "a range of width 2 pi (within 1e-4) is periodic." },
	{ .name = "beta_dot", .type = GB_F_CUSTOM, .off = BSN(axis[2]), .custom = &gb_fc_axis,
	  .arg = &gb_bsn_dflt_axis[2], .check = gb_bsn_check_grid, .doc = "beta_dot "
	  "(rad/s): a fixed value or {from, to, count}. At most 3.2e7 cells in all." },
	{ .name = NULL }
};

/*
 * model.torque: T-periodic from tau0 = phase T on (see the file comment). Checked at the
 * phase row (after the model's), since tau0 depends on both; the pointer names the
 * torque's member.
 */
static int gb_bsn_check_torque(gb_fctx *c, const gb_fdesc *f, const char *ptr,
			       gb_problem *p)
{
	const gb_bsn_job *j = c->spec;
	gb_error err = { 0 };
	char at[sizeof err.field + 8];

	(void)f;
	(void)ptr;
	if (gb_shooting_torque_fits(&j->torque, c->T, j->phase * c->T, NULL, &err) == GB_OK)
		return 0;
	snprintf(at, sizeof at, "/model/%s", err.field[0] ? err.field : "torque");
	return gb_problem_set(p, 422, "invalid-combination", NULL, at, "the basin's map is "
			      "the flow over one period T from tau = phase T = %.17g: %s",
			      j->phase * c->T, err.msg);
}

static const gb_model_arg gb_bsn_model_arg = { BSN(torque) };

const gb_fdesc gb_basin_rows[] = {
	{ .name = "kind", .type = GB_F_KIND },
	{ .name = "model", .type = GB_F_CUSTOM, .off = BSN(model), .custom = &gb_fc_model,
	  .arg = &gb_bsn_model_arg, .doc = "The parameters; a torque must repeat with the "
	  "forcing period T from the section time tau = phase T on (t_on <= phase T; "
	  "constant, omega a whole multiple of eta, or a square wave of whole cycles per "
	  "T)." },
	{ .name = "grid", .type = GB_F_OBJECT, .off = 0, .sub = gb_bsn_grid_rows,
	  .flags = GB_FD_ABSENT_EMPTY, .doc = "The cells: each of x1, beta, beta_dot a fixed "
	  "value or a range; a section scene fixes one axis." },
	{ .name = "phase", .type = GB_F_NUMBER, .off = BSN(phase),
	  .flags = GB_FD_MIN | GB_FD_MAX | GB_FD_MAX_OPEN | GB_FD_OMIT_DEFAULT, .lo = 0,
	  .hi = 1, .dflt = 0, .check = gb_bsn_check_torque, .doc = "Section phase, a "
	  "fraction of the forcing period T: the map is the flow over one T from tau = "
	  "phase T and samples at tau = (phase + n) T; the states of the grid, the "
	  "attractors' points and the labels are those of that section.",
	  .form = "{\"group\":\"Basin\"}" },
	{ .name = "attractors", .type = GB_F_CUSTOM, .off = 0, .custom = &gb_fc_given,
	  .doc = "Given attractors (e.g. a zoom window's, found on a larger region): a list "
	  "of {points: [[x1, beta, beta_dot], ...]}, each one cycle of a stable periodic "
	  "orbit in map order (verified by shooting; refused when not an attractor), or "
	  "{from_job: id} of an earlier basin job (its periodic attractors, inlined). They "
	  "are ids 1 .. n; attractors they miss are still found." },
	{ .name = "method", .type = GB_F_ENUM, .off = BSN(method), .names = gb_bsn_methods,
	  .dflt = GB_BSN_AUTO, .check = gb_bsn_check_method, .doc = "micm: node images of "
	  "every grid node, the interpolated map, true integration where it matters; lazy: "
	  "MICM making only the node images the trajectories come near; direct: every cell "
	  "integrated; auto: micm for a 3-D grid, lazy for a section scene.",
	  .form = "{\"group\":\"Basin\"}" },
	{ .name = "capture", .type = GB_F_NUMBER, .off = BSN(capture),
	  .flags = GB_FD_MIN | GB_FD_MIN_OPEN | GB_FD_MAX, .lo = 0, .hi = 1, .dflt = 1e-2,
	  .doc = "A trajectory within this of a known attractor's point (max norm, beta "
	  "modulo 2 pi) on two consecutive section samples goes to it.",
	  .form = "{\"group\":\"Basin\"}" },
	{ .name = "max_periods", .type = GB_F_INTEGER, .off = BSN(max_periods),
	  .flags = GB_FD_MIN | GB_FD_MAX, .lo = 20, .hi = 10000, .dflt = 400,
	  .doc = "Forcing periods one cell is integrated at most (then a recurrent set).",
	  .form = "{\"group\":\"Basin\"}" },
	{ .name = "check_cells", .type = GB_F_INTEGER, .off = BSN(check_cells),
	  .flags = GB_FD_MIN | GB_FD_MAX, .lo = 0, .hi = 20000, .dflt = 1000,
	  .doc = "Cells sampled (fixed pseudo-random choice, with repetition; every cell "
	  "when the grid has no more) whose label is checked by true integration "
	  "(accuracy.check); 0: none.", .form = "{\"group\":\"Basin\"}" },
	{ .name = "integrator", .type = GB_F_CUSTOM, .off = BSN(integ),
	  .custom = &gb_fc_integrator, .arg = &gb_bsn_rules, .check = gb_bsn_check_integ,
	  .doc = "dop853 (the batched stepper) and its tolerances; no hmax. Default rtol "
	  "1e-8, atol rtol / 100.", .form = "{\"label\":\"Integrator\"}" },
	{ .name = "image_rtol", .type = GB_F_NUMBER, .off = BSN(image_rtol),
	  .flags = GB_FD_MIN | GB_FD_MIN_OPEN | GB_FD_MAX | GB_FD_OMIT_DEFAULT, .lo = 0,
	  .hi = 1e-3, .dflt = GB_BASIN_IMAGE_RTOL, .doc = "rtol of the node images of "
	  "micm and lazy (atol scaled alike): an image only has to land in the right "
	  "lattice box, so it may be looser than the integrator's rtol; the settling of "
	  "boundary cells, the shooting of candidates and the sample check integrate at "
	  "the integrator's tolerance (and settle from the cell's own state when the "
	  "images are looser).", .form = "{\"group\":\"Basin\"}" },
	{ .name = NULL }
};

/* The slabs kept for the next run, freed (with mu, or alone). */
static void gb_bsn_kept_free(gb_bsn_crew *w)
{
	size_t k;

	for (k = 0; w->kept != NULL && k < w->nkept; k++)
		free(w->kept[k]);
	free(w->kept);
	free(w->keptlen);
	w->kept = NULL;
	w->keptlen = NULL;
	w->nkept = 0;
}

/* The recorded settle tasks and the round's loaded marks, freed (with mu, or alone). */
static void gb_bsn_rows_free(gb_bsn_crew *w)
{
	size_t i;

	for (i = 0; w->rows != NULL && i < w->nrows; i++)
		free(w->rows[i].bytes);
	free(w->rows);
	free(w->loaded);
	w->rows = NULL;
	w->nrows = 0;
	w->loaded = NULL;
}

static void gb_bsn_crew_free(gb_bsn_crew *w)
{
	if (w == NULL)
		return;
	gb_bsn_kept_free(w);
	gb_bsn_rows_free(w);
	gb_basin_free(w->b);
	gb_basin_result_clear(&w->res);
	pthread_cond_destroy(&w->cv);
	pthread_mutex_destroy(&w->mu);
	free(w);
}

static int gb_bsn_parse(const json_t *root, void *spec, gb_problem *p)
{
	gb_bsn_job *j = spec;
	gb_fctx c = { .root = root, .spec = spec };

	if (gb_desc_parse(gb_basin_rows, root, "", &c, p))
		return -1;
	j->crew = calloc(1, sizeof *j->crew);
	if (j->crew == NULL)
		return gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
	if (pthread_mutex_init(&j->crew->mu, NULL) != 0) {
		free(j->crew);
		j->crew = NULL;
		return gb_problem_set(p, 500, "out-of-memory", NULL, "", "no mutex");
	}
	if (pthread_cond_init(&j->crew->cv, NULL) != 0) {
		pthread_mutex_destroy(&j->crew->mu);
		free(j->crew);
		j->crew = NULL;
		return gb_problem_set(p, 500, "out-of-memory", NULL, "", "no condition");
	}
	return 0;
}

static void gb_bsn_clear(void *spec)
{
	gb_bsn_job *j = spec;

	int k;

	gb_bsn_crew_free(j->crew);
	j->crew = NULL;
	for (k = 0; k < GB_BASIN_GIVEN_MAX; k++) {
		free(j->given[k].points);
		j->given[k].points = NULL;
		free(j->given_raw[k]);
		j->given_raw[k] = NULL;
	}
	j->ngiven = 0;
}

static size_t gb_bsn_ntasks(const void *spec)
{
	const gb_bsn_job *j = spec;
	double cells = (double)j->axis[0].count * (double)j->axis[1].count *
		       (double)j->axis[2].count;

	return cells < GB_BSN_SMALL ? 1 : GB_BSN_TASKS;
}

/* ---- the crew ------------------------------------------------------------------------ */

static double gb_bsn_now(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Progress: images end at GB_BSN_W_IMG (micm), the map at GB_BSN_W_MAP (lazy: the map
 * makes the node images, so it is most of the work; direct: the seeds only), settling
 * (rounds, each half of what is left) at GB_BSN_W_SETTLE, the check at GB_BSN_W_CHECK,
 * then the fractal measures. */
#define GB_BSN_W_IMG 0.45
#define GB_BSN_W_MAP 0.55
#define GB_BSN_W_SETTLE 0.85
#define GB_BSN_W_CHECK 0.95

/*
 * A core call's progress as the job's fraction. A sequential step's (slot -1) is
 * lo + width f. A core task of a parallel phase run by crew task `slot` records its own f
 * in part[slot], and the job's fraction is the phase's lo + width (done + the parts of
 * the core tasks in flight) / ntask, whichever crew task reports it. Every report goes
 * through the crew's frac, the largest so far: the fraction never goes back (a core task
 * taken while an earlier one is still running, a round that needs more work than the
 * last), and each crew task reports the whole job's (the kind's shared_progress: the
 * scheduler takes the largest, so fewer workers than crew tasks do not make it lag).
 */
typedef struct gb_bsn_prog {
	gb_progress_fn fn;
	void *ctx;
	double lo, width;
	gb_bsn_crew *w;             /* the crew */
	int slot;                   /* the crew task running a core task, or -1 */
} gb_bsn_prog;

static int gb_bsn_progress(double f, void *ctx)
{
	gb_bsn_prog *g = ctx;
	gb_bsn_crew *w = g->w;
	double F;
	int k;

	if (!(f >= 0))
		f = 0;
	if (f > 1)
		f = 1;
	pthread_mutex_lock(&w->mu);
	if (g->slot >= 0) {
		double sum = (double)w->done;

		w->part[g->slot] = f;
		for (k = 0; k < GB_BSN_TASKS; k++)
			sum += w->part[k];
		F = w->lo + w->width * sum / (double)w->ntask;
	} else {
		F = g->lo + g->width * f;
	}
	if (F > w->frac)
		w->frac = F;
	F = w->frac;
	pthread_mutex_unlock(&w->mu);
	return g->fn != NULL ? g->fn(F, g->ctx) : 0;
}

static void gb_bsn_spec(const gb_bsn_job *j, gb_basin_spec *s)
{
	memset(s, 0, sizeof *s);
	s->model = j->model;
	memcpy(s->axis, j->axis, sizeof s->axis);
	s->method = j->method == GB_BSN_DIRECT ? GB_BASIN_DIRECT : GB_BASIN_MICM;
	s->lazy = j->method == GB_BSN_LAZY;
	s->rtol = j->integ.ode.rtol;
	s->atol = j->integ.ode.atol;
	s->image_rtol = j->image_rtol;
	s->isa = GB_BATCH_AUTO;
	s->capture = j->capture;
	s->max_periods = j->max_periods;
	s->torque = j->torque;
	s->phase = j->phase;
	s->ngiven = j->ngiven;
	s->given = j->given;
}

/* Is cell c (of labels l, shape n) next to a cell of another label (face neighbours)? */
static int gb_bsn_on_boundary(const int16_t *l, const long n[3], long c)
{
	long i[3] = { c / (n[1] * n[2]), (c / n[2]) % n[1], c % n[2] };
	long st[3] = { n[1] * n[2], n[2], 1 };
	int a;

	for (a = 0; a < 3; a++) {
		if (i[a] > 0 && l[c - st[a]] != l[c])
			return 1;
		if (i[a] + 1 < n[a] && l[c + st[a]] != l[c])
			return 1;
	}
	return 0;
}

/* The sample check (sequential). */
static gb_status gb_bsn_check_run(const gb_bsn_job *j, gb_bsn_crew *w, gb_bsn_prog *g,
				  gb_problem *p)
{
	const gb_basin_result *r = &w->res;
	uint64_t s = 0x9E3779B97F4A7C15ull ^ (uint64_t)r->ncells;
	double t0 = gb_bsn_now();
	long k, n = j->check_cells;
	int all = n >= r->ncells;        /* every cell once */

	memset(&w->chk, 0, sizeof w->chk);
	if (all)
		n = r->ncells;
	for (k = 0; k < n; k++) {
		gb_error err = {0};
		double x[3];
		long c;
		int lab, inner;
		gb_status rc;

		if (all) {
			c = k;
		} else {
			s = s * 6364136223846793005ull + 1442695040888963407ull;
			c = (long)((s >> 11) % (uint64_t)r->ncells);
		}
		if (g->fn != NULL && gb_bsn_progress((double)k / (double)n, g))
			return gb_core_failed(GB_ECANCELED, &err, p);
		gb_basin_cell_state(w->b, c, x);
		rc = gb_basin_classify_state(w->b, x, &lab, &err);
		if (rc != GB_OK)
			return gb_core_failed(rc, &err, p);
		inner = !gb_bsn_on_boundary(r->labels, r->shape, c);
		w->chk.cells++;
		w->chk.agree += lab == r->labels[c];
		w->chk.inner += inner;
		w->chk.inner_agree += inner && lab == r->labels[c];
	}
	w->chk.wall_s = gb_bsn_now() - t0;
	return GB_OK;
}

/* The fractal measures of the labels (sequential); none on a grid too small for them. */
static gb_status gb_bsn_fractal(gb_bsn_crew *w, gb_bsn_prog *g, gb_problem *p)
{
	const gb_basin_result *r = &w->res;
	uint16_t *u = malloc((size_t)r->ncells * sizeof *u);
	gb_fractal_spec fs;
	gb_error err = {0};
	gb_status rc;
	long c;

	w->have_fractal = 0;
	if (u == NULL) {
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		return GB_ENOMEM;
	}
	for (c = 0; c < r->ncells; c++)
		u[c] = (uint16_t)(r->labels[c] + 1);
	memset(&fs, 0, sizeof fs);
	fs.grid.labels = u;
	fs.grid.dims = 3;
	memcpy(fs.grid.n, r->shape, sizeof fs.grid.n);
	fs.grid.unknown = 0;
	rc = gb_fractal_run(&fs, g->fn != NULL ? gb_bsn_progress : NULL, g, &w->fr, &err);
	free(u);
	if (rc == GB_EINVAL)        /* too few cells along an axis for boxes */
		return GB_OK;
	if (rc != GB_OK)
		return gb_core_failed(rc, &err, p);
	w->have_fractal = 1;
	return GB_OK;
}

static gb_status gb_bsn_load(const gb_bsn_job *j, gb_bsn_crew *w, gb_problem *p);
static size_t gb_bsn_nunits(const void *spec);
static gb_status gb_bsn_slab_task(const gb_bsn_job *j, gb_bsn_crew *w, size_t k,
				  gb_progress_fn progress, void *ctx, gb_bsn_prog *g,
				  gb_problem *p);

/*
 * The settle tasks of round w->round (n tasks) that an earlier attempt recorded, loaded
 * into the basin in place of running them (the sequential step, the crew owned), marked
 * in w->loaded; a row that is not the round's task (another split, another build: the
 * core checks and changes nothing) is run after all. The count loaded.
 */
static size_t gb_bsn_round_load(gb_bsn_crew *w, size_t n, gb_progress_fn fn, void *ctx)
{
	unsigned char *loaded = NULL;
	size_t i, got = 0;

	for (i = 0; i < w->nrows; i++) {
		gb_bsn_row *r = &w->rows[i];
		gb_error err = {0};

		if (r->round != w->round || r->bytes == NULL)
			continue;
		if (r->k < n && loaded == NULL)
			loaded = calloc(n, 1);
		if (r->k < n && loaded != NULL && !loaded[r->k] &&
		    gb_basin_settle_task_load(w->b, r->k, r->bytes, r->len, &err) == GB_OK) {
			loaded[r->k] = 1;
			got++;
		}
		free(r->bytes);
		r->bytes = NULL;
	}
	pthread_mutex_lock(&w->mu);
	free(w->loaded);
	w->loaded = loaded;
	pthread_mutex_unlock(&w->mu);
	if (got > 0)
		gb_report_note(fn, ctx, "settling round %zu: %zu of its %zu tasks were recorded by "
			       "an earlier attempt: not run again", w->round + 1, got, n);
	return got;
}

/* Settle task k of round `round` just ran in a task with a sink that records: its bytes
 * (those of gb_job_stage_run) to the sink under the round's key, so that a restart, or
 * `gimbal run --mpi` on the same store, takes it. Nothing when the bytes cannot be made
 * (out of memory: the task is run again by a restart). */
static void gb_bsn_record(const gb_bsn_job *j, gb_bsn_crew *w, size_t k, size_t round,
			  gb_progress_fn progress, void *ctx)
{
	unsigned char *bytes = NULL;
	gb_error err = {0};
	size_t len = 0;

	if (gb_basin_settle_task_save(w->b, k, &bytes, &len, &err) == GB_OK)
		gb_report_row(progress, ctx, GB_JOB_ROUND_KEY(gb_bsn_nunits(j), round) + k,
			      bytes, len);
	free(bytes);
}

/*
 * The sequential step after a parallel phase (or at the start), with the crew unlocked
 * but owned (phase GB_CREW_SEQ). Sets the next phase's tasks, or DONE.
 */
static gb_status gb_bsn_step(const gb_bsn_job *j, gb_bsn_crew *w, int after,
			     gb_progress_fn fn, void *ctx, gb_problem *p)
{
	gb_bsn_prog g = { fn, ctx, 0, 0, w, -1 };
	gb_error err = {0};
	gb_status rc = GB_OK;
	size_t n, got;

	if (after == GB_CREW_NEW) {
		gb_basin_spec s;

		w->t0 = gb_bsn_now();
		gb_report_stage(fn, ctx, "setup", NULL, 0);
		gb_bsn_spec(j, &s);
		/* rounds shared by ranks, or recorded a task at a time (the daemon's, which
		 * `gimbal run --mpi` can take, and back): more, smaller tasks, the same split
		 * everywhere; the labels do not depend on it (basin.h) */
		if (w->staged || j->method == GB_BSN_MICM)
			s.task_cells = GB_BSN_STAGE_TASK_CELLS;
		w->round = 0;
		w->b = gb_basin_new(&s, &err);
		if (w->b == NULL)
			return gb_core_failed(err.code != GB_OK ? err.code : GB_ENOMEM, &err, p);
		n = gb_basin_image_tasks(w->b);
		w->wall_img = w->wall_map = w->wall_settle = 0;
		w->t_mark = gb_bsn_now();
		if (n > 0 && w->pre != NULL) {
			rc = gb_bsn_load(j, w, p);
			if (rc != GB_OK)
				return rc;
			n = 0;
		}
		w->slabs = n > 0 && gb_bsn_nunits(j) > 0;
		if (w->slabs)    /* the units' slabs: the same node images, recordable */
			n = gb_bsn_nunits(j);
		if (n > 0) {
			w->phase = GB_CREW_IMAGES;
			w->ntask = n;
			w->next = w->done = 0;
			w->lo = 0;
			w->width = GB_BSN_W_IMG;
			return GB_OK;
		}
		after = GB_CREW_IMAGES;
	}
	if (after == GB_CREW_IMAGES) {
		double hi = j->method == GB_BSN_DIRECT ? 0.05 : GB_BSN_W_MAP, t = gb_bsn_now();

		w->wall_img = t - w->t_mark;
		pthread_mutex_lock(&w->mu);
		gb_bsn_kept_free(w);   /* loaded, or computed after all */
		w->slabs = 0;
		pthread_mutex_unlock(&w->mu);
		g.lo = gb_basin_image_tasks(w->b) > 0 ? GB_BSN_W_IMG : 0;
		g.width = hi - g.lo;
		gb_report_stage(fn, ctx, "cell map", NULL, 0);
		rc = gb_basin_map(w->b, fn != NULL ? gb_bsn_progress : NULL, &g, &err);
		if (rc != GB_OK)
			return gb_core_failed(rc, &err, p);
		w->t_mark = gb_bsn_now();
		w->wall_map = w->t_mark - t;
		w->lo = hi;
		w->round = 0;
	} else if (after != GB_CREW_DONE) {        /* after a settle round */
		rc = gb_basin_settle_reduce(w->b, NULL, NULL, &err);
		if (rc != GB_OK)
			return gb_core_failed(rc, &err, p);
		w->lo += w->width;
		w->round++;
	}
	/* after == GB_CREW_DONE: a staged reduce's rounds are over, the rest follows */
	n = after == GB_CREW_DONE ? 0 : gb_basin_settle_tasks(w->b);
	got = 0;
	while (n > 0 && !w->staged && w->nrows > 0) {
		/* rounds recorded by an earlier attempt: a whole one is reduced at once */
		got = gb_bsn_round_load(w, n, fn, ctx);
		if (got < n)
			break;
		rc = gb_basin_settle_reduce(w->b, NULL, NULL, &err);
		if (rc != GB_OK)
			return gb_core_failed(rc, &err, p);
		w->lo += 0.5 * (GB_BSN_W_SETTLE - w->lo);
		w->round++;
		got = 0;
		g.lo = w->lo;
		g.width = 0;
		if (fn != NULL && gb_bsn_progress(0, &g))   /* a stop between two rounds */
			return gb_core_failed(GB_ECANCELED, &err, p);
		n = gb_basin_settle_tasks(w->b);
	}
	if (n > 0) {
		/* each round half of what is left of the settling share */
		w->width = 0.5 * (GB_BSN_W_SETTLE - w->lo);
		w->phase = GB_CREW_SETTLE;
		w->ntask = n;
		w->next = 0;
		w->done = got;
		return GB_OK;
	}
	pthread_mutex_lock(&w->mu);
	gb_bsn_rows_free(w);       /* the rounds are over */
	pthread_mutex_unlock(&w->mu);
	if (after != GB_CREW_DONE)
		w->wall_settle = gb_bsn_now() - w->t_mark;
	if (w->staged && after != GB_CREW_DONE) {
		w->phase = GB_CREW_SEQ;
		w->ntask = 0;
		return GB_OK;
	}
	rc = gb_basin_result_get(w->b, &w->res, &err);
	if (rc != GB_OK)
		return gb_core_failed(rc, &err, p);
	g.lo = GB_BSN_W_SETTLE;
	g.width = GB_BSN_W_CHECK - GB_BSN_W_SETTLE;
	gb_report_stage(fn, ctx, "direct check", NULL, 0);
	rc = gb_bsn_check_run(j, w, &g, p);
	if (rc != GB_OK)
		return rc;
	g.lo = GB_BSN_W_CHECK;
	g.width = 1 - g.lo;
	gb_report_stage(fn, ctx, "fractal measures", NULL, 0);
	rc = gb_bsn_fractal(w, &g, p);
	if (rc != GB_OK)
		return rc;
	if (fn != NULL)
		(void)gb_bsn_progress(1, &g);   /* the end (a stop here is too late to matter) */
	w->wall_s = gb_bsn_now() - w->t0;
	w->phase = GB_CREW_DONE;
	return GB_OK;
}

/* Reset a failed crew once no task is inside (a later run starts afresh). With mu. */
static void gb_bsn_leave(gb_bsn_crew *w)
{
	w->active--;
	if (w->active == 0 && w->phase == GB_CREW_FAILED) {
		gb_bsn_rows_free(w);
		gb_basin_free(w->b);
		w->b = NULL;
		gb_basin_result_clear(&w->res);
		memset(&w->res, 0, sizeof w->res);
		w->phase = GB_CREW_NEW;
		w->frac = 0;
		memset(w->part, 0, sizeof w->part);
	}
}

static gb_status gb_bsn_task(const void *spec, size_t i, gb_progress_fn progress, void *ctx,
			     void **out, gb_problem *p)
{
	const gb_bsn_job *j = spec;
	gb_bsn_crew *w = j->crew;
	gb_status rc = GB_OK;

	*out = NULL;
	pthread_mutex_lock(&w->mu);
	w->active++;
	for (;;) {
		int ph = w->phase;

		if (ph == GB_CREW_FAILED) {
			*p = w->prob;
			rc = w->fail;
			break;
		}
		if (ph == GB_CREW_DONE)
			break;
		while (ph == GB_CREW_SETTLE && w->loaded != NULL && w->next < w->ntask &&
		       w->loaded[w->next])
			w->next++;      /* loaded from a record: not run */
		if (ph == GB_CREW_NEW || ((ph == GB_CREW_IMAGES || ph == GB_CREW_SETTLE) &&
					  w->next < w->ntask)) {
			size_t k = w->next++, round = w->round;
			double lo = w->lo, width = w->width, ntask = (double)w->ntask;
			gb_bsn_prog g = { progress, ctx, lo, width, w,
					  ph == GB_CREW_NEW ? -1 : (int)(i % GB_BSN_TASKS) };
			gb_error err = {0};
			int last = 0;

			if (ph == GB_CREW_NEW)
				w->phase = GB_CREW_SEQ;
			pthread_mutex_unlock(&w->mu);
			if (ph == GB_CREW_IMAGES)  /* once a task: a stage of the job's tasks */
				gb_report_stage(progress, ctx, "node images", NULL, 0);
			else if (ph == GB_CREW_SETTLE)
				gb_report_stage(progress, ctx, "settling", "round",
						(double)(round + 1));
			if (ph == GB_CREW_NEW)
				rc = gb_bsn_step(j, w, GB_CREW_NEW, progress, ctx, p);
			else if (ph == GB_CREW_IMAGES && w->slabs)
				rc = gb_bsn_slab_task(j, w, k, progress, ctx, &g, p);
			else if (ph == GB_CREW_IMAGES)
				rc = gb_basin_image_task(w->b, k, progress ? gb_bsn_progress : NULL,
							 &g, &err);
			else
				rc = gb_basin_settle_task(w->b, k, progress ? gb_bsn_progress
							  : NULL, &g, &err);
			if (rc == GB_OK && ph == GB_CREW_SETTLE && gb_bsn_nunits(j) > 1 &&
			    gb_report_wants_rows(progress, ctx))
				gb_bsn_record(j, w, k, round, progress, ctx);
			if (rc != GB_OK && ph != GB_CREW_NEW && !(ph == GB_CREW_IMAGES &&
								     w->slabs))
				rc = gb_core_failed(rc, &err, p);
			pthread_mutex_lock(&w->mu);
			if (rc == GB_OK && w->phase == GB_CREW_FAILED) {
				*p = w->prob;   /* another task failed meanwhile */
				rc = w->fail;
			}
			if (ph != GB_CREW_NEW)
				w->part[g.slot] = 0;
			if (rc == GB_OK && ph != GB_CREW_NEW) {
				w->done++;
				if (w->lo + w->width * (double)w->done / ntask > w->frac)
					w->frac = w->lo + w->width * (double)w->done / ntask;
				last = w->done == w->ntask;
				if (last)
					w->phase = GB_CREW_SEQ;
			}
			if (rc == GB_OK && last) {
				pthread_mutex_unlock(&w->mu);
				rc = gb_bsn_step(j, w, ph, progress, ctx, p);
				pthread_mutex_lock(&w->mu);
			}
			if (rc != GB_OK && w->phase != GB_CREW_FAILED) {
				w->phase = GB_CREW_FAILED;
				w->fail = rc;
				w->prob = *p;
			} else if (rc != GB_OK) {
				*p = w->prob;   /* the first failure is the job's */
				rc = w->fail;
			}
			pthread_cond_broadcast(&w->cv);
			if (rc != GB_OK)
				break;
			continue;
		}
		/* another crew task is doing the rest of this phase or its step: wait */
		{
			struct timespec ts;
			double f = w->frac;

			pthread_mutex_unlock(&w->mu);
			if (progress != NULL && progress(f, ctx)) {
				gb_error err = {0};

				pthread_mutex_lock(&w->mu);
				rc = gb_core_failed(GB_ECANCELED, &err, p);
				if (w->phase != GB_CREW_FAILED) {
					w->phase = GB_CREW_FAILED;
					w->fail = rc;
					w->prob = *p;
				}
				pthread_cond_broadcast(&w->cv);
				break;
			}
			pthread_mutex_lock(&w->mu);
			if (w->phase != ph)
				continue;
			clock_gettime(CLOCK_REALTIME, &ts);
			ts.tv_nsec += 20000000L;
			if (ts.tv_nsec >= 1000000000L) {
				ts.tv_sec++;
				ts.tv_nsec -= 1000000000L;
			}
			pthread_cond_timedwait(&w->cv, &w->mu, &ts);
		}
	}
	gb_bsn_leave(w);
	pthread_mutex_unlock(&w->mu);
	return rc;
}

static void gb_bsn_free_task(void *out)
{
	free(out);
}

/* ---- result -------------------------------------------------------------------------- */

static gb_status gb_bsn_set_real_or_null(json_t *obj, const char *base, const char *key,
					 double v, gb_problem *p)
{
	if (!isfinite(v))
		return gb_enc_set_new(obj, base, key, json_null(), p);
	return gb_enc_set_real(obj, base, key, v, p);
}

static const char gb_b64[] =
	"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/* base64 (padded) of n bytes into a new string; NULL on ENOMEM. */
static char *gb_bsn_base64(const unsigned char *s, size_t n)
{
	char *o = malloc(4 * ((n + 2) / 3) + 1), *q = o;
	size_t i;

	if (o == NULL)
		return NULL;
	for (i = 0; i + 2 < n; i += 3) {
		unsigned v = (unsigned)s[i] << 16 | (unsigned)s[i + 1] << 8 | s[i + 2];

		*q++ = gb_b64[v >> 18];
		*q++ = gb_b64[(v >> 12) & 63];
		*q++ = gb_b64[(v >> 6) & 63];
		*q++ = gb_b64[v & 63];
	}
	if (i < n) {
		unsigned v = (unsigned)s[i] << 16 | (i + 1 < n ? (unsigned)s[i + 1] << 8 : 0);

		*q++ = gb_b64[v >> 18];
		*q++ = gb_b64[(v >> 12) & 63];
		*q++ = i + 1 < n ? gb_b64[(v >> 6) & 63] : '=';
		*q++ = '=';
	}
	*q = '\0';
	return o;
}

/* The labels object: bytes, deflated, base64. */
static gb_status gb_bsn_enc_labels(json_t *doc, const gb_basin_result *r, gb_problem *p)
{
	size_t n = (size_t)r->ncells;
	unsigned char *u = malloc(n ? n : 1);
	uLongf zn = compressBound((uLong)n);
	unsigned char *z = malloc(zn);
	char *b64 = NULL;
	json_t *o = NULL;
	gb_status rc;
	size_t c;

	if (u == NULL || z == NULL)
		goto nomem;
	for (c = 0; c < n; c++)
		u[c] = (unsigned char)(r->labels[c] + 1);
	if (compress2(z, &zn, u, (uLong)n, 6) != Z_OK)
		goto nomem;
	b64 = gb_bsn_base64(z, zn);
	if (b64 == NULL)
		goto nomem;
	o = json_pack("{s:s,s:s,s:[I,I,I],s:s,s:i,s:I,s:s}", "encoding", "zlib+base64",
		      "dtype", "uint8", "shape", (json_int_t)r->shape[0],
		      (json_int_t)r->shape[1], (json_int_t)r->shape[2], "order",
		      "C: x1 slowest, beta_dot fastest; cell (i, j, k) at (i n_beta + j) "
		      "n_beta_dot + k", "unknown", 0, "compressed_bytes", (json_int_t)zn,
		      "data", b64);
	free(u);
	free(z);
	free(b64);
	return gb_enc_set_new(doc, "", "labels", o, p);
nomem:
	free(u);
	free(z);
	free(b64);
	rc = GB_ENOMEM;
	gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
	return rc;
}

static json_t *gb_bsn_axis_json(const gb_basin_axis *a)
{
	if (a->count == 1)
		return json_real(a->from);
	return json_pack("{s:f,s:f,s:I}", "from", a->from, "to", a->to, "count",
			 (json_int_t)a->count);
}

static gb_status gb_bsn_enc_attr(json_t *doc, const gb_bsn_job *j, const gb_basin_result *r,
				 gb_problem *p)
{
	json_t *arr = json_array();
	long *edge = calloc((size_t)r->nattr + 1, sizeof *edge);
	double T = gb_model_period(&j->model);
	gb_status rc = gb_enc_set_new(doc, "", "attractors", arr, p);
	long c;
	int a;

	if (rc != GB_OK) {
		free(edge);
		return rc;
	}
	if (edge == NULL) {
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		return GB_ENOMEM;
	}
	for (c = 0; c < r->ncells; c++)
		if (r->labels[c] >= 0 && gb_bsn_on_boundary(r->labels, r->shape, c))
			edge[r->labels[c]]++;
	for (a = 0; rc == GB_OK && a < r->nattr; a++) {
		const gb_basin_attractor *t = &r->attr[a];
		json_t *o = json_object(), *pts = NULL;
		char base[48];

		snprintf(base, sizeof base, "/attractors/%d", a);
		if (o == NULL || json_array_append_new(arr, o) != 0) {
			rc = GB_ENOMEM;
			gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
			break;
		}
		rc = gb_enc_set_new(o, base, "id", json_integer(a + 1), p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(o, base, "type", json_string(
				t->type == GB_BASIN_PERIODIC ? "periodic" : "recurrent"), p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(o, base, "period", json_integer(t->period), p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(o, base, "turns", json_integer((json_int_t)t->turns),
					    p);
		if (rc == GB_OK)
			rc = gb_bsn_set_real_or_null(o, base, "winding", t->winding, p);
		if (rc == GB_OK) {
			char pb[64];

			snprintf(pb, sizeof pb, "%s/points", base);
			rc = gb_enc_rows3(t->points, (size_t)t->npoints, pb, &pts, p);
			if (rc == GB_OK)
				rc = gb_enc_set_new(o, base, "points", pts, p);
		}
		if (rc == GB_OK && t->type == GB_BASIN_PERIODIC && isfinite(t->mult_max) &&
		    t->mult_max > 0 && t->period > 0) {
			rc = gb_enc_set_real(o, base, "multiplier_max", t->mult_max, p);
			if (rc == GB_OK)
				rc = gb_enc_set_real(o, base, "largest_exponent",
						     log(t->mult_max) / ((double)t->period * T), p);
		}
		if (rc == GB_OK)
			rc = gb_enc_set_new(o, base, "verified", json_boolean(t->verified), p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(o, base, "given", json_boolean(t->given), p);
		if (rc == GB_OK)
			rc = gb_enc_set_new(o, base, "cells", json_integer((json_int_t)t->cells),
					    p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(o, base, "fraction", t->fraction, p);
		if (rc == GB_OK)
			rc = gb_enc_set_real(o, base, "fraction_uncertainty",
					     (double)edge[a] / (double)r->ncells, p);
	}
	free(edge);
	return rc;
}

static gb_status gb_bsn_enc_fractal(json_t *doc, const gb_bsn_crew *w, gb_problem *p)
{
	const gb_fractal_result *f = &w->fr;
	const char *b = "/fractal";
	json_t *o;
	gb_status rc;

	if (!w->have_fractal)
		return gb_enc_set_new(doc, "", "fractal", json_null(), p);
	o = json_object();
	rc = gb_enc_set_new(doc, "", "fractal", o, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, b, "dims", json_integer(f->dims), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, b, "eps", json_pack("[i,i]", f->eps[0],
							   f->eps[f->n_eps - 1]), p);
	if (rc == GB_OK)
		rc = gb_bsn_set_real_or_null(o, b, "uncertainty_exponent", f->alpha, p);
	if (rc == GB_OK)
		rc = gb_bsn_set_real_or_null(o, b, "uncertainty_exponent_error",
					     f->alpha_error, p);
	if (rc == GB_OK)
		rc = gb_bsn_set_real_or_null(o, b, "dimension", f->dimension, p);
	if (rc == GB_OK)
		rc = gb_bsn_set_real_or_null(o, b, "uncertainty_exponent_direct",
					     f->alpha_direct, p);
	if (rc == GB_OK)
		rc = gb_bsn_set_real_or_null(o, b, "uncertainty_exponent_direct_error",
					     f->alpha_direct_error, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, b, "entropy_eps", json_integer(f->entropy_eps), p);
	if (rc == GB_OK)
		rc = gb_bsn_set_real_or_null(o, b, "Sb", f->Sb, p);
	if (rc == GB_OK)
		rc = gb_bsn_set_real_or_null(o, b, "Sbb", f->Sbb, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, b, "verdict", json_string(
			gb_fractal_verdict_str(f->verdict)), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, b, "rule", json_string("fractal when Sbb > log 2 "
			"(sufficient, Daza 2016), or when the boundary exists and alpha + 2 "
			"alpha_error < 0.8 (the exponent clearly below a smooth boundary's 1)"), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(o, b, "fractal", json_boolean(
			f->verdict == GB_FRACTAL_FRACTAL || (isfinite(f->alpha) &&
			isfinite(f->alpha_error) && f->alpha + 2 * f->alpha_error < 0.8 &&
			f->verdict != GB_FRACTAL_NO_BOUNDARY)), p);
	return rc;
}

static gb_status gb_bsn_enc_acc(json_t *doc, const gb_bsn_job *j, const gb_bsn_crew *w,
				size_t ntasks, gb_problem *p)
{
	const gb_basin_result *r = &w->res;
	const gb_basin_stats *s = &r->stats;
	json_t *acc = json_object(), *cost = json_object(), *chk = json_object();
	const char *a = "/accuracy", *c = "/cost";
	gb_status rc = gb_enc_set_new(doc, "", "accuracy", acc, p);

	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "cost", cost, p);
	else
		json_decref(cost);
	if (rc == GB_OK)
		rc = gb_enc_set_new(acc, a, "check", chk, p);
	else
		json_decref(chk);
	if (rc != GB_OK)
		return rc;
	rc = gb_integrator_encode(acc, a, &j->integ, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(acc, a, "batched", json_string("dop853 (batched, "
			"per-lane step control, the widest SIMD path)"), p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(acc, a, "image_rtol", j->image_rtol, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(acc, a, "image_tolerance", json_string(
			"node images (micm, lazy) at image_rtol; settling, shooting and the "
			"check at the integrator's rtol, settling from the cell's own state "
			"when image_rtol > rtol. Measured at gamma 2.9 against direct at rtol "
			"1e-8: labels agree on 99.94 % (images at 1e-8) and 99.96 .. 99.99 % "
			"(1e-7 .. 1e-3) of the 101^2 section scene, 99.99 % and 100 % of a 31^3 "
			"grid; this job's own agreement is check"), p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(acc, a, "capture", j->capture, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(acc, a, "max_periods", json_integer(j->max_periods), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(acc, a, "fraction_uncertainty", json_string(
			"share of the grid's cells with the attractor's label and a face "
			"neighbour of another label (the resolution bound)"), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(acc, a, "largest_exponent", json_string(
			"periodic attractors: log(multiplier_max) / (period T); none for a "
			"recurrent set"), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(chk, a, "cells", json_integer(w->chk.cells), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(chk, a, "agree", json_integer(w->chk.agree), p);
	if (rc == GB_OK)
		rc = gb_bsn_set_real_or_null(chk, a, "agreement", w->chk.cells ?
			(double)w->chk.agree / (double)w->chk.cells : NAN, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(chk, a, "off_boundary_cells", json_integer(w->chk.inner),
				    p);
	if (rc == GB_OK)
		rc = gb_bsn_set_real_or_null(chk, a, "off_boundary_agreement", w->chk.inner ?
			(double)w->chk.inner_agree / (double)w->chk.inner : NAN, p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(chk, a, "how", json_string(
			"cells picked by a fixed LCG (with repetition; every cell once when "
			"check_cells >= the grid's cells), each integrated from its state against the "
			"attractors found (no new one), up to max_periods"), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(cost, c, "node_images", json_integer(s->node_images), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(cost, c, "lazy_images", json_integer(s->lazy_images), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(cost, c, "integrations", json_integer(s->settled), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(cost, c, "periods", json_integer(s->periods), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(cost, c, "interp_steps", json_integer(s->interp_steps), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(cost, c, "steps", json_integer((json_int_t)s->steps), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(cost, c, "settle_rounds", json_integer(s->settle_rounds),
				    p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(cost, c, "tasks", json_integer((json_int_t)ntasks), p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(cost, c, "wall_s", w->wall_s, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(cost, c, "cells_per_second", w->wall_s > 0 ?
				     (double)r->ncells / w->wall_s : 0, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(cost, c, "wall_image_s", w->wall_img, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(cost, c, "wall_map_s", w->wall_map, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(cost, c, "wall_settle_s", w->wall_settle, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(cost, c, "wall_check_s", w->chk.wall_s, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(cost, c, "wall_fractal_s", w->have_fractal ?
				     w->fr.wall_s : 0, p);
	return rc;
}

static gb_status gb_bsn_reduce(const void *spec, void *const *outs, size_t n, char **result,
			       size_t *len, gb_problem *p)
{
	const gb_bsn_job *j = spec;
	gb_bsn_crew *w = j->crew;
	const gb_basin_result *r = &w->res;
	json_t *doc = json_object(), *grid;
	gb_status rc;
	int k;

	(void)outs;
	pthread_mutex_lock(&w->mu);
	if (w->phase != GB_CREW_DONE) {
		pthread_mutex_unlock(&w->mu);
		json_decref(doc);
		gb_problem_set(p, 500, "job-failed", NULL, "", "basin: reduce before the tasks "
			       "ended");
		return GB_EINVAL;
	}
	rc = gb_enc_set_new(doc, "", "kind", json_string("basin"), p);
	grid = json_object();
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "grid", grid, p);
	else
		json_decref(grid);
	for (k = 0; rc == GB_OK && k < 3; k++)
		rc = gb_enc_set_new(grid, "/grid", gb_bsn_axis_names[k],
				    gb_bsn_axis_json(&j->axis[k]), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(grid, "/grid", "beta_periodic",
				    json_boolean(r->beta_periodic), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(grid, "/grid", "cells", json_integer(r->ncells), p);
	if (rc == GB_OK)
		rc = gb_enc_set_new(doc, "", "method", json_string(gb_bsn_methods[j->method]),
				    p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(doc, "", "phase", j->phase, p);
	if (rc == GB_OK)
		rc = gb_bsn_enc_attr(doc, j, r, p);
	if (rc == GB_OK)
		rc = gb_bsn_enc_labels(doc, r, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(doc, "", "unknown_share",
				     (double)r->unknown / (double)r->ncells, p);
	if (rc == GB_OK)
		rc = gb_enc_set_real(doc, "", "boundary_share", r->boundary_share, p);
	if (rc == GB_OK)
		rc = gb_bsn_enc_fractal(doc, w, p);
	if (rc == GB_OK)
		rc = gb_bsn_enc_acc(doc, j, w, n, p);
	if (rc == GB_OK)
		rc = gb_enc_dump(doc, result, len, p);
	json_decref(doc);
	/* reset: a run of the same job computes again */
	gb_basin_free(w->b);
	w->b = NULL;
	gb_basin_result_clear(&w->res);
	memset(&w->res, 0, sizeof w->res);
	w->phase = GB_CREW_NEW;
	w->frac = 0;
	pthread_mutex_unlock(&w->mu);
	return rc;
}

/* ---- units: the node images in slabs (wire.c, `gimbal run --mpi`) -------------------- */

/*
 * A MICM job's units are slabs of its grid's cells (in cell order) whose node images one
 * unit computes (gb_basin_image_range on a gb_basin of node images only: no per-cell
 * arrays, so a rank holds one slab); the reduce loads them all into the crew's basin
 * instead of running the image tasks (gb_basin_image_load) and runs the crew's tasks in
 * order as gb_job_run does, then the crew's reduce: the same node images to the bit and
 * the same counts (the slabs start at multiples of the lockstep block, basin.h), hence
 * the same bytes but the cost block's wall times. The interpolated map, the settling,
 * the check and the fractal measures run where the reduce runs (rank 0): they need the
 * whole grid in memory. Slabs: at least GB_BSN_SLAB_MIN cells, at most GB_BSN_SLABS_MAX
 * of them (a 303^3 grid: 4096 slabs of 6784 cells, 163 kB of bytes each). Lazy and
 * direct jobs have no node images to split: one unit, the whole job.
 * Bytes of a slab: gb_bsn_slab_head, 3 m doubles D, m state bytes (m = c1 - c0).
 */
#define GB_BSN_SLAB_MIN 1024
#define GB_BSN_SLABS_MAX 4096

typedef struct gb_bsn_slab_head {
	int64_t c0, c1;             /* the slab's cells */
	uint64_t steps;             /* accepted steps of its integrations */
} gb_bsn_slab_head;

static long gb_bsn_ncells(const gb_bsn_job *j)
{
	return j->axis[0].count * j->axis[1].count * j->axis[2].count;
}

static long gb_bsn_slab_cells(const gb_bsn_job *j)
{
	long N = gb_bsn_ncells(j), u = (N + GB_BSN_SLABS_MAX - 1) / GB_BSN_SLABS_MAX;

	u = (u + GB_BASIN_IMAGE_ALIGN - 1) / GB_BASIN_IMAGE_ALIGN * GB_BASIN_IMAGE_ALIGN;
	return u < GB_BSN_SLAB_MIN ? GB_BSN_SLAB_MIN : u;
}

static size_t gb_bsn_nunits(const void *spec)
{
	const gb_bsn_job *j = spec;
	long u = gb_bsn_slab_cells(j);

	if (j->method != GB_BSN_MICM)
		return 0;
	return (size_t)((gb_bsn_ncells(j) + u - 1) / u);
}

/* Slab k's cells. */
static void gb_bsn_slab(const gb_bsn_job *j, size_t k, long *c0, long *c1)
{
	long u = gb_bsn_slab_cells(j), N = gb_bsn_ncells(j);

	*c0 = (long)k * u;
	*c1 = *c0 + u < N ? *c0 + u : N;
}

static gb_status gb_bsn_run_unit(const void *spec, size_t k, gb_progress_fn progress,
				 void *ctx, gb_wire *w, gb_problem *p)
{
	const gb_bsn_job *j = spec;
	gb_bsn_slab_head h;
	gb_basin_spec s;
	gb_error err = {0};
	gb_basin *b = NULL;
	double *D = NULL;
	uint8_t *st = NULL;
	unsigned long steps = 0;
	gb_status rc = GB_OK;
	long c0, c1;
	size_t m;

	gb_bsn_slab(j, k, &c0, &c1);
	m = (size_t)(c1 - c0);
	gb_bsn_spec(j, &s);
	s.images_only = 1;
	b = gb_basin_new(&s, &err);
	if (b == NULL)
		return gb_core_failed(err.code != GB_OK ? err.code : GB_ENOMEM, &err, p);
	D = malloc(3 * m * sizeof *D);
	st = malloc(m);
	if (D == NULL || st == NULL) {
		rc = GB_ENOMEM;
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		goto out;
	}
	rc = gb_basin_image_range(b, c0, c1, D, st, &steps, progress, ctx, &err);
	if (rc != GB_OK) {
		gb_core_failed(rc, &err, p);
		goto out;
	}
	h.c0 = c0;
	h.c1 = c1;
	h.steps = steps;
	gb_wire_put(w, &h, sizeof h);
	gb_wire_put(w, D, 3 * m * sizeof *D);
	gb_wire_put(w, st, m);
out:
	free(D);
	free(st);
	gb_basin_free(b);
	return rc;
}

/* The crew's node images from the slabs (gb_bsn_step, in place of the image tasks). */
static gb_status gb_bsn_load(const gb_bsn_job *j, gb_bsn_crew *w, gb_problem *p)
{
	long u = gb_bsn_slab_cells(j);
	double *D = malloc(3 * (size_t)u * sizeof *D);
	uint8_t *st = malloc((size_t)u);
	gb_status rc = GB_OK;
	size_t k;

	if (D == NULL || st == NULL) {
		rc = GB_ENOMEM;
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
	}
	for (k = 0; k < w->npre && rc == GB_OK; k++) {
		gb_wire_rd *r = &w->pre[k];
		gb_bsn_slab_head h;
		gb_error err = {0};
		long c0, c1;
		size_t m;

		gb_bsn_slab(j, k, &c0, &c1);
		m = (size_t)(c1 - c0);
		if (gb_wire_get(r, &h, sizeof h) || h.c0 != c0 || h.c1 != c1 ||
		    gb_wire_get(r, D, 3 * m * sizeof *D) || gb_wire_get(r, st, m) ||
		    r->at != r->len ||
		    gb_basin_image_load(w->b, c0, c1, D, st, (unsigned long)h.steps, &err) !=
		    GB_OK) {
			rc = GB_EINVAL;
			gb_problem_set(p, 500, "job-failed", NULL, "", "the output of unit %zu is "
				       "not this job's slab of node images (cells %ld to %ld)%s%s",
				       k, c0, c1 - 1, err.msg[0] ? ": " : "", err.msg);
		}
	}
	free(D);
	free(st);
	return rc;
}

/*
 * The crew's image task k when its image phase is over the job's slabs (the daemon's
 * workers, gb_job_run): slab k's node images loaded from the bytes an earlier attempt
 * recorded, or computed (gb_basin_image_range: reads the basin only) and reported to the
 * sink as unit k's bytes (those of gb_bsn_run_unit, so a restart, or `gimbal run --mpi`
 * on the same store, can take them), then loaded into the grid (under mu: the load
 * counts into the basin's stats). The same node images and counts as the image tasks
 * (basin.h), so the same bytes.
 */
static gb_status gb_bsn_slab_task(const gb_bsn_job *j, gb_bsn_crew *w, size_t k,
				  gb_progress_fn progress, void *ctx, gb_bsn_prog *g,
				  gb_problem *p)
{
	gb_bsn_slab_head h;
	gb_error err = {0};
	unsigned char *kept = NULL;
	size_t keptlen = 0, m;
	double *D;
	uint8_t *st;
	unsigned long steps = 0;
	gb_status rc = GB_OK;
	long c0, c1;

	gb_bsn_slab(j, k, &c0, &c1);
	m = (size_t)(c1 - c0);
	pthread_mutex_lock(&w->mu);
	if (w->kept != NULL && k < w->nkept) {
		kept = w->kept[k];      /* taken: this task only */
		keptlen = w->keptlen[k];
		w->kept[k] = NULL;
	}
	pthread_mutex_unlock(&w->mu);
	if (kept != NULL) {
		gb_wire_rd r = { kept, keptlen, 0, 0 };
		size_t at;

		if (gb_wire_get(&r, &h, sizeof h) == 0 && h.c0 == c0 && h.c1 == c1 &&
		    gb_wire_has(&r, 3 * m, sizeof *D) && r.len - r.at == 3 * m * sizeof *D + m) {
			at = r.at;
			D = malloc(3 * m * sizeof *D);
			st = malloc(m ? m : 1);
			if (D != NULL && st != NULL) {
				memcpy(D, kept + at, 3 * m * sizeof *D);
				memcpy(st, kept + at + 3 * m * sizeof *D, m);
				pthread_mutex_lock(&w->mu);
				rc = gb_basin_image_load(w->b, c0, c1, D, st, (unsigned long)h.steps,
							 &err);
				pthread_mutex_unlock(&w->mu);
			} else {
				rc = GB_ENOMEM;
			}
			free(D);
			free(st);
			free(kept);
			if (rc == GB_OK) {
				if (progress != NULL)
					(void)gb_bsn_progress(1, g);
				return GB_OK;
			}
			if (rc == GB_ENOMEM)
				return gb_core_failed(rc, &err, p);
			memset(&err, 0, sizeof err);   /* not this slab's: computed after all */
		} else {
			free(kept);
		}
	}
	D = malloc(3 * m * sizeof *D);
	st = malloc(m ? m : 1);
	if (D == NULL || st == NULL) {
		free(D);
		free(st);
		gb_problem_set(p, 500, "out-of-memory", NULL, "", "out of memory");
		return GB_ENOMEM;
	}
	rc = gb_basin_image_range(w->b, c0, c1, D, st, &steps,
				  progress ? gb_bsn_progress : NULL, g, &err);
	if (rc == GB_OK) {
		pthread_mutex_lock(&w->mu);
		rc = gb_basin_image_load(w->b, c0, c1, D, st, steps, &err);
		pthread_mutex_unlock(&w->mu);
	}
	if (rc == GB_OK && progress != NULL) {
		gb_wire out;

		gb_wire_init(&out);
		h.c0 = c0;
		h.c1 = c1;
		h.steps = steps;
		gb_wire_put(&out, &h, sizeof h);
		gb_wire_put(&out, D, 3 * m * sizeof *D);
		gb_wire_put(&out, st, m);
		if (!out.failed)
			gb_report_unit(progress, ctx, k, out.s, out.len);
		gb_wire_clear(&out);
	}
	free(D);
	free(st);
	return rc != GB_OK ? gb_core_failed(rc, &err, p) : GB_OK;
}

/* gb_job_units_preload: copies of the recorded slabs (past the header) for the next run. */
static size_t gb_bsn_preload_units(const void *spec, gb_wire_rd *r, size_t n)
{
	gb_bsn_crew *w = ((const gb_bsn_job *)spec)->crew;
	size_t k, kept = 0;

	if (n != gb_bsn_nunits(spec))
		return 0;
	pthread_mutex_lock(&w->mu);
	if (w->phase != GB_CREW_NEW || w->active != 0) {
		pthread_mutex_unlock(&w->mu);
		return 0;
	}
	gb_bsn_kept_free(w);
	w->kept = calloc(n, sizeof *w->kept);
	w->keptlen = calloc(n, sizeof *w->keptlen);
	if (w->kept == NULL || w->keptlen == NULL) {
		gb_bsn_kept_free(w);
		pthread_mutex_unlock(&w->mu);
		return 0;
	}
	w->nkept = n;
	for (k = 0; k < n; k++) {
		size_t len = r[k].s != NULL ? r[k].len - r[k].at : 0;

		if (r[k].s == NULL || (w->kept[k] = malloc(len ? len : 1)) == NULL)
			continue;
		memcpy(w->kept[k], r[k].s + r[k].at, len);
		w->keptlen[k] = len;
		kept++;
	}
	pthread_mutex_unlock(&w->mu);
	return kept;
}

/* gb_job_rounds_preload: copies of the recorded settle tasks for the next run. */
static size_t gb_bsn_preload_rounds(const void *spec, size_t n, const size_t *keys,
				    const unsigned char *const *bytes, const size_t *lens)
{
	gb_bsn_crew *w = ((const gb_bsn_job *)spec)->crew;
	size_t nu = gb_bsn_nunits(spec), i, kept = 0;

	pthread_mutex_lock(&w->mu);
	if (w->phase != GB_CREW_NEW || w->active != 0 || nu < 2) {
		pthread_mutex_unlock(&w->mu);
		return 0;
	}
	gb_bsn_rows_free(w);
	w->rows = calloc(n, sizeof *w->rows);
	for (i = 0; w->rows != NULL && i < n; i++) {
		gb_bsn_row *r = &w->rows[kept];

		if (keys[i] < nu || bytes[i] == NULL ||
		    (r->bytes = malloc(lens[i] ? lens[i] : 1)) == NULL)
			continue;
		memcpy(r->bytes, bytes[i], lens[i]);
		r->len = lens[i];
		r->round = (keys[i] - nu) >> 20;
		r->k = (keys[i] - nu) & (((size_t)1 << 20) - 1);
		kept++;
	}
	w->nrows = kept;
	pthread_mutex_unlock(&w->mu);
	return kept;
}

/* Crew tasks i0, i0 + step, ... < n on one thread (their first failure kept). */
typedef struct gb_bsn_crew_arg {
	const void *spec;
	size_t i0, step, n;
	gb_status rc;
	gb_problem p;
} gb_bsn_crew_arg;

static void *gb_bsn_crew_main(void *arg)
{
	gb_bsn_crew_arg *a = arg;
	size_t i;

	a->rc = GB_OK;
	for (i = a->i0; i < a->n && a->rc == GB_OK; i += a->step) {
		void *out = NULL;

		a->rc = gb_bsn_task(a->spec, i, NULL, NULL, &out, &a->p);
		gb_bsn_free_task(out);
	}
	return NULL;
}

/*
 * The crew's tasks on up to one thread a core of this machine (the caller's included),
 * as the daemon's workers run them: the settling rounds of the reduce of a job run as
 * units use the reducing process's cores (rank 0's node) rather than one. The labels do
 * not depend on the threads (basin.h), so neither do the bytes. A thread that cannot be
 * started leaves its tasks to the caller.
 */
static gb_status gb_bsn_crew_run(const void *spec, size_t ntasks, gb_problem *p)
{
	gb_bsn_crew_arg a[GB_BSN_TASKS];
	pthread_t th[GB_BSN_TASKS];
	int started[GB_BSN_TASKS] = { 0 };
	long cores = sysconf(_SC_NPROCESSORS_ONLN);
	size_t t, nt = ntasks < GB_BSN_TASKS ? ntasks : GB_BSN_TASKS;
	gb_status rc = GB_OK;

	if (cores >= 1 && (size_t)cores < nt)
		nt = (size_t)cores;
	if (nt < 1)
		nt = 1;
	for (t = 0; t < nt; t++) {
		a[t] = (gb_bsn_crew_arg){ spec, t, nt, ntasks, GB_OK, { 0 } };
		if (t > 0)
			started[t] = pthread_create(&th[t], NULL, gb_bsn_crew_main, &a[t]) == 0;
	}
	gb_bsn_crew_main(&a[0]);
	for (t = 1; t < nt; t++) {
		if (started[t])
			pthread_join(th[t], NULL);
		else
			gb_bsn_crew_main(&a[t]);
	}
	for (t = 0; t < nt && rc == GB_OK; t++)
		if (a[t].rc != GB_OK) {
			rc = a[t].rc;
			*p = a[t].p;
		}
	return rc;
}

static gb_status gb_bsn_reduce_units(const void *spec, size_t ntasks, gb_wire_rd *r,
				     size_t n, char **result, size_t *len, gb_problem *p)
{
	const gb_bsn_job *j = spec;
	gb_bsn_crew *w = j->crew;
	gb_status rc = GB_OK;

	if (n != gb_bsn_nunits(spec)) {
		gb_problem_set(p, 500, "job-failed", NULL, "", "basin: %zu units, not the job's "
			       "%zu", n, gb_bsn_nunits(spec));
		return GB_EINVAL;
	}
	pthread_mutex_lock(&w->mu);
	if (w->phase != GB_CREW_NEW || w->active != 0) {
		pthread_mutex_unlock(&w->mu);
		gb_problem_set(p, 500, "job-failed", NULL, "", "basin: units reduced while the "
			       "job runs");
		return GB_EINVAL;
	}
	w->pre = r;
	w->npre = n;
	pthread_mutex_unlock(&w->mu);
	rc = gb_bsn_crew_run(spec, ntasks, p);
	pthread_mutex_lock(&w->mu);
	w->pre = NULL;
	w->npre = 0;
	pthread_mutex_unlock(&w->mu);
	if (rc == GB_OK)
		rc = gb_bsn_reduce(spec, NULL, ntasks, result, len, p);
	return rc;
}

/* ---- the reduce of the units in stages (api.h gb_job_stage_*) ------------------------ */

/*
 * The settling rounds of the reduce shared by processes (`gimbal run --mpi` ranks), each
 * holding its own crew: every process loads the same slabs and runs the same map, so all
 * hold the same basin; a round's settle tasks (GB_BSN_STAGE_TASK_CELLS cells each, so
 * that ranks have tasks to share; the labels do not depend on it, basin.h) run anywhere,
 * their bytes (core basin_bytes.inc) are loaded everywhere, and each process runs the
 * round's reduce, so all hold the same basin again. Only the process that finishes
 * (gb_bsn_stage_finish) runs the check and the fractal measures and encodes. The crew's
 * tasks are not used meanwhile (phase GB_CREW_SETTLE or SEQ with staged set); abort or
 * finish resets the crew as gb_bsn_reduce does.
 */
static void gb_bsn_stage_abort(const void *spec)
{
	gb_bsn_crew *w = ((const gb_bsn_job *)spec)->crew;

	pthread_mutex_lock(&w->mu);
	if (w->staged) {
		gb_basin_free(w->b);
		w->b = NULL;
		gb_basin_result_clear(&w->res);
		memset(&w->res, 0, sizeof w->res);
		w->phase = GB_CREW_NEW;
		w->frac = 0;
		w->staged = 0;
		w->pre = NULL;
		w->npre = 0;
	}
	pthread_mutex_unlock(&w->mu);
}

static gb_status gb_bsn_stage_begin(const void *spec, gb_wire_rd *r, size_t n,
				    gb_problem *p)
{
	const gb_bsn_job *j = spec;
	gb_bsn_crew *w = j->crew;
	gb_status rc;

	if (n != gb_bsn_nunits(spec) || n == 0) {
		gb_problem_set(p, 500, "job-failed", NULL, "", "basin: %zu units, not the job's "
			       "%zu", n, gb_bsn_nunits(spec));
		return GB_EINVAL;
	}
	pthread_mutex_lock(&w->mu);
	if (w->phase != GB_CREW_NEW || w->active != 0) {
		pthread_mutex_unlock(&w->mu);
		gb_problem_set(p, 500, "job-failed", NULL, "", "basin: a staged reduce while the "
			       "job runs");
		return GB_EINVAL;
	}
	w->phase = GB_CREW_SEQ;
	w->staged = 1;
	w->pre = r;
	w->npre = n;
	pthread_mutex_unlock(&w->mu);
	rc = gb_bsn_step(j, w, GB_CREW_NEW, NULL, NULL, p);
	pthread_mutex_lock(&w->mu);
	w->pre = NULL;
	w->npre = 0;
	pthread_mutex_unlock(&w->mu);
	if (rc != GB_OK)
		gb_bsn_stage_abort(spec);
	return rc;
}

/* The crew of a staged reduce, or NULL with p filled. */
static gb_bsn_crew *gb_bsn_staged(const void *spec, gb_problem *p)
{
	gb_bsn_crew *w = ((const gb_bsn_job *)spec)->crew;

	if (!w->staged || w->b == NULL) {
		gb_problem_set(p, 500, "job-failed", NULL, "", "basin: no staged reduce begun");
		return NULL;
	}
	return w;
}

static size_t gb_bsn_stage_tasks(const void *spec)
{
	gb_bsn_crew *w = ((const gb_bsn_job *)spec)->crew;

	return w->staged && w->phase == GB_CREW_SETTLE ? w->ntask : 0;
}

static gb_status gb_bsn_stage_run(const void *spec, size_t k, gb_wire *out, gb_problem *p)
{
	gb_bsn_crew *w = gb_bsn_staged(spec, p);
	gb_error err = {0};
	unsigned char *bytes = NULL;
	size_t len = 0;
	gb_status rc;

	if (w == NULL)
		return GB_EINVAL;
	rc = gb_basin_settle_task(w->b, k, NULL, NULL, &err);
	if (rc == GB_OK)
		rc = gb_basin_settle_task_save(w->b, k, &bytes, &len, &err);
	if (rc != GB_OK)
		return gb_core_failed(rc, &err, p);
	gb_wire_put(out, bytes, len);
	free(bytes);
	return GB_OK;
}

static gb_status gb_bsn_stage_load(const void *spec, size_t k, const unsigned char *bytes,
				   size_t len, gb_problem *p)
{
	gb_bsn_crew *w = gb_bsn_staged(spec, p);
	gb_error err = {0};
	gb_status rc;

	if (w == NULL)
		return GB_EINVAL;
	rc = gb_basin_settle_task_load(w->b, k, bytes, len, &err);
	if (rc == GB_EINVAL) {
		gb_problem_set(p, 500, "job-failed", NULL, "", "basin: %s", err.msg);
		return rc;
	}
	return rc != GB_OK ? gb_core_failed(rc, &err, p) : GB_OK;
}

static gb_status gb_bsn_stage_reduce(const void *spec, gb_problem *p)
{
	const gb_bsn_job *j = spec;
	gb_bsn_crew *w = gb_bsn_staged(spec, p);

	if (w == NULL)
		return GB_EINVAL;
	if (w->phase != GB_CREW_SETTLE) {
		gb_problem_set(p, 500, "job-failed", NULL, "", "basin: no settling round to end");
		return GB_EINVAL;
	}
	w->phase = GB_CREW_SEQ;
	return gb_bsn_step(j, w, GB_CREW_SETTLE, NULL, NULL, p);
}

static gb_status gb_bsn_stage_finish(const void *spec, size_t ntasks, char **result,
				     size_t *len, gb_problem *p)
{
	const gb_bsn_job *j = spec;
	gb_bsn_crew *w = gb_bsn_staged(spec, p);
	gb_status rc;

	if (w == NULL)
		return GB_EINVAL;
	if (w->phase != GB_CREW_SEQ) {
		gb_problem_set(p, 500, "job-failed", NULL, "", "basin: the settling rounds are "
			       "not over");
		return GB_EINVAL;
	}
	rc = gb_bsn_step(j, w, GB_CREW_DONE, NULL, NULL, p);
	if (rc == GB_OK) {
		w->staged = 0;
		rc = gb_bsn_reduce(spec, NULL, ntasks, result, len, p);  /* resets the crew */
	}
	if (rc != GB_OK)
		gb_bsn_stage_abort(spec);
	return rc;
}

const gb_kind gb_kind_basin = {
	.name = "basin",
	.spec_size = sizeof(gb_bsn_job),
	.parse = gb_bsn_parse,
	.doc = "Basins of attraction of the stroboscopic map on a grid of (x1, beta, "
	       "beta_dot) (the paper's Figs 13-17): every attractor found and verified, "
	       "each cell's label (compressed), the boundary's fractal measures, and the "
	       "labels checked by true integration on a sample of cells.",
	.fields = gb_basin_rows,
	.clear = gb_bsn_clear,
	.ntasks = gb_bsn_ntasks,
	.run_task = gb_bsn_task,
	.free_task = gb_bsn_free_task,
	.reduce = gb_bsn_reduce,
	.shared_progress = 1,
	.unit_size = sizeof(gb_bsn_slab_head),
	.nunits = gb_bsn_nunits,
	.run_unit = gb_bsn_run_unit,
	.reduce_units = gb_bsn_reduce_units,
	.stage_begin = gb_bsn_stage_begin,
	.stage_tasks = gb_bsn_stage_tasks,
	.stage_run = gb_bsn_stage_run,
	.stage_load = gb_bsn_stage_load,
	.stage_reduce = gb_bsn_stage_reduce,
	.stage_finish = gb_bsn_stage_finish,
	.stage_abort = gb_bsn_stage_abort,
	.preload_units = gb_bsn_preload_units,
	.preload_rounds = gb_bsn_preload_rounds,
};
