/*
 * test_units.c: the job's work as portable units (api.h gb_job_nunits, wire.c). Reference:
 * gb_job_run in one thread. For a fixed-mode bifurcation (batched and with the exponent),
 * a Lyapunov sweep, a stability chart, control scans (batched and scalar rows) and a
 * single control run, a simulate, a basin section (one unit) and a 3-D basin grid
 * (its node images in slabs), every unit run on its
 * own, its bytes copied into a fresh buffer (as an MPI message or a store row would
 * carry them) and reduced, gives gb_job_run's text byte for byte once the cost block
 * (wall times) is cut from both. Units run in reverse order, so that order cannot
 * matter. Truncated bytes, one byte more, and a unit of another kind are refused with a
 * 500 problem, never misread.
 *
 * The staged reduce (gb_job_stage_*, the settling rounds that `gimbal run --mpi` shares
 * over its ranks) of the 3-D basin grid on two parsed copies of the job, as two ranks:
 * each round's even tasks run on the first, odd ones on the second, every task's bytes
 * loaded into the other (and once into the one that ran it): both finish with gb_job_run's
 * text (cost aside, and the cost block's counts too: rounds, integrations, periods, steps:
 * a loaded task brings its tally); a task's bytes offered as another task's are refused.
 *
 * The rounds recorded inside the tasks (the daemon's records: the sink's unit callback
 * with keys GB_JOB_ROUND_KEY(units, round) + task, api.h) of the 3-D basin grid, given
 * back to a fresh copy of the job (gb_job_units_preload, gb_job_rounds_preload) but the
 * last task of every round of two or more tasks, and one row under another task's key:
 * that copy's gb_job_run loads the rest and runs those, with gb_job_run's text and cost
 * counts; the rows are the bytes gb_job_stage_run gives for the same task (what `gimbal
 * run --mpi` records), byte for byte.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api/api.h"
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

/* The text with its "cost":{...} member (and the comma before it) cut, in place. */
static void gb_cut_cost(char *s)
{
	char *c = strstr(s, ",\"cost\":{"), *e;
	int depth = 0;

	if (c == NULL)
		return;
	for (e = c + 8; *e != '\0'; e++) {
		depth += *e == '{';
		depth -= *e == '}';
		if (depth == 0)
			break;
	}
	if (*e == '\0')
		return;
	memmove(c, e + 1, strlen(e + 1) + 1);
}

/* The text with every "wall...": and "cells_per_second": member cut, in place (what
 * differs between two runs of one job in its cost block). */
static void gb_cut_walls(char *s)
{
	static const char *const keys[] = { "\"wall", "\"cells_per_second\"" };
	int i;

	for (i = 0; i < 2; i++) {
		char *c;

		while ((c = strstr(s, keys[i])) != NULL) {
			char *e = c;

			while (*e != '\0' && *e != ',' && *e != '}')
				e++;
			if (*e == ',')
				e++;
			else if (c > s && c[-1] == ',')
				c--;
			memmove(c, e, strlen(e) + 1);
		}
	}
}

/* Units of job in reverse order, reduced; the result text (malloc'd) or NULL. */
static char *gb_by_units(const gb_job *job, unsigned char ***keep, size_t **keep_len,
			 size_t *n_out)
{
	size_t n = gb_job_nunits(job), i, len = 0;
	unsigned char **b = calloc(n, sizeof *b);
	size_t *l = calloc(n, sizeof *l);
	char *result = NULL;
	gb_problem p;

	for (i = n; i-- > 0;) {
		unsigned char *bytes = NULL;

		if (gb_job_run_unit(job, i, NULL, NULL, &bytes, &l[i], &p) != GB_OK) {
			fprintf(stderr, "unit %zu: %s\n", i, p.detail);
			goto out;
		}
		b[i] = malloc(l[i] ? l[i] : 1);   /* a copy, as a message carries them */
		memcpy(b[i], bytes, l[i]);
		free(bytes);
	}
	if (gb_job_reduce_units(job, (const unsigned char *const *)b, l, &result, &len,
				&p) != GB_OK)
		fprintf(stderr, "reduce: %s\n", p.detail);
	GB_CHECK(result == NULL || strlen(result) == len, "reduced length");
out:
	*keep = b;
	*keep_len = l;
	*n_out = n;
	return result;
}

static void gb_check_kind(const char *spec, size_t want_units, const gb_job *other)
{
	const char *text = gb_q(spec);
	gb_problem p;
	gb_job *job = gb_job_parse(text, strlen(text), &p);
	unsigned char **b = NULL;
	size_t *l = NULL, n = 0, len = 0, i;
	char *ref = NULL, *got;

	GB_CHECK(job != NULL, "parse %s", text);
	if (job == NULL)
		return;
	GB_CHECK(gb_job_nunits(job) == want_units, "%s: %zu units, want %zu", gb_job_kind(job),
		 gb_job_nunits(job), want_units);
	GB_CHECK(gb_job_run(job, NULL, NULL, &ref, &len, &p) == GB_OK, "run %s",
		 gb_job_kind(job));
	got = gb_by_units(job, &b, &l, &n);
	GB_CHECK(got != NULL, "%s by units", gb_job_kind(job));
	if (ref != NULL && got != NULL) {
		gb_cut_cost(ref);
		gb_cut_cost(got);
		GB_CHECK(strcmp(ref, got) == 0, "%s: units give the one-thread bytes (cost "
			 "aside)\n  one: %.300s\n  units: %.300s", gb_job_kind(job), ref, got);
	}
	if (got != NULL && n > 1) {
		char *r2 = NULL;
		size_t keep = l[n - 1];

		/* the last unit cut short by one byte, then one byte too many */
		l[n - 1] = keep - 1;
		GB_CHECK(gb_job_reduce_units(job, (const unsigned char *const *)b, l, &r2, &len,
					     &p) != GB_OK && r2 == NULL && p.status == 500,
			 "%s: truncated unit refused", gb_job_kind(job));
		b[n - 1] = realloc(b[n - 1], keep + 1);
		b[n - 1][keep] = 0;
		l[n - 1] = keep + 1;
		GB_CHECK(gb_job_reduce_units(job, (const unsigned char *const *)b, l, &r2, &len,
					     &p) != GB_OK && r2 == NULL && p.status == 500,
			 "%s: a unit with trailing bytes refused", gb_job_kind(job));
		l[n - 1] = keep;
		if (other != NULL) {
			unsigned char *ob = NULL;
			size_t ol = 0;

			/* another kind's unit in place of unit 0 */
			GB_CHECK(gb_job_run_unit(other, 0, NULL, NULL, &ob, &ol, &p) == GB_OK,
				 "other unit");
			free(b[0]);
			b[0] = ob;
			l[0] = ol;
			GB_CHECK(gb_job_reduce_units(job, (const unsigned char *const *)b, l, &r2,
						     &len, &p) != GB_OK && r2 == NULL &&
				 strstr(p.detail, "another build") != NULL,
				 "%s: a unit of another kind refused (%s)", gb_job_kind(job),
				 p.detail);
		}
	}
	for (i = 0; i < n; i++)
		free(b[i]);
	free(b);
	free(l);
	free(ref);
	free(got);
	gb_job_free(job);
}

/* Round tasks split over two copies a and b of one job, as ranks; both finish. */
static void gb_check_staged(const char *spec)
{
	const char *text = gb_q(spec);
	gb_problem p;
	gb_job *job[2] = { gb_job_parse(text, strlen(text), &p), NULL };
	unsigned char **u = NULL;
	size_t *ul = NULL, n = 0, len = 0, i, rounds = 0, tasks = 0, loads = 0;
	char *ref = NULL, *got[2] = { NULL, NULL }, *r;
	int c, ok = 1;

	job[1] = gb_job_parse(text, strlen(text), &p);
	GB_CHECK(job[0] != NULL && job[1] != NULL, "parse %s", text);
	if (job[0] == NULL || job[1] == NULL)
		goto out;
	GB_CHECK(gb_job_staged(job[0]), "a 3-D micm basin job has a staged reduce");
	GB_CHECK(gb_job_run(job[0], NULL, NULL, &ref, &len, &p) == GB_OK, "run");
	r = gb_by_units(job[0], &u, &ul, &n);   /* the units (and the plain reduce) */
	free(r);
	for (c = 0; c < 2 && ok; c++)
		ok = gb_job_stage_begin(job[c], (const unsigned char *const *)u, ul, &p) ==
		     GB_OK;
	GB_CHECK(ok, "stage begin: %s", ok ? "" : p.detail);
	while (ok && gb_job_stage_tasks(job[0]) > 0) {
		size_t m = gb_job_stage_tasks(job[0]), k;

		GB_CHECK(gb_job_stage_tasks(job[1]) == m, "round %zu: the same tasks", rounds);
		for (k = 0; k < m && ok; k++) {
			unsigned char *b = NULL;
			size_t bl = 0;
			int at = (int)(k % 2);

			ok = gb_job_stage_run(job[at], k, &b, &bl, &p) == GB_OK;
			GB_CHECK(ok, "round %zu task %zu: %s", rounds, k, ok ? "" : p.detail);
			if (ok && m > 1 && rounds == 0 && k == 0)   /* not task 1's */
				GB_CHECK(gb_job_stage_load(job[1 - at], 1, b, bl, &p) != GB_OK &&
					 p.status == 500, "task 0's bytes refused as task 1's");
			if (ok)
				ok = gb_job_stage_load(job[1 - at], k, b, bl, &p) == GB_OK;
			if (ok && k == 0)
				ok = gb_job_stage_load(job[at], k, b, bl, &p) == GB_OK;
			GB_CHECK(ok, "load task %zu: %s", k, ok ? "" : p.detail);
			loads += ok;
			free(b);
			tasks++;
		}
		for (c = 0; c < 2 && ok; c++)
			ok = gb_job_stage_reduce(job[c], &p) == GB_OK;
		GB_CHECK(ok, "round %zu reduce: %s", rounds, ok ? "" : p.detail);
		rounds++;
	}
	GB_CHECK(tasks >= 2, "settle tasks to share (%zu in %zu rounds)", tasks, rounds);
	for (c = 0; c < 2 && ok; c++) {
		GB_CHECK(gb_job_stage_finish(job[c], &got[c], &len, &p) == GB_OK, "finish %d: %s",
			 c, p.detail);
		if (got[c] != NULL && ref != NULL) {
			gb_cut_walls(got[c]);
			if (c == 0)
				gb_cut_walls(ref);
			GB_CHECK(strcmp(ref, got[c]) == 0, "copy %d: the staged reduce gives the "
				 "one-thread bytes (cost aside)\n  one: %.300s\n  staged: %.300s", c,
				 ref, got[c]);
		}
	}
	printf("staged: %zu rounds, %zu tasks, %zu loads\n", rounds, tasks, loads);
out:
	for (c = 0; c < 2; c++) {
		gb_job_stage_abort(job[c]);
		gb_job_free(job[c]);
		free(got[c]);
	}
	for (i = 0; i < n; i++)
		free(u[i]);
	free(u);
	free(ul);
	free(ref);
}

/* What a run with a recording sink reports: the rows past the units. */
typedef struct gb_rows {
	size_t nunits, n;
	size_t key[4096];
	unsigned char *b[4096];
	size_t l[4096];
} gb_rows;

static void gb_rows_unit(size_t i, const unsigned char *bytes, size_t len, void *ctx)
{
	gb_rows *r = ctx;

	if (i < r->nunits || r->n == 4096)
		return;
	r->key[r->n] = i;
	r->b[r->n] = malloc(len ? len : 1);
	memcpy(r->b[r->n], bytes, len);
	r->l[r->n++] = len;
}

/* The rounds recorded by a run through the tasks, taken by another copy's gb_job_run. */
static void gb_check_rounds(const char *spec)
{
	const char *text = gb_q(spec);
	gb_problem p;
	gb_job *job = gb_job_parse(text, strlen(text), &p), *again = NULL, *st = NULL;
	static gb_rows rows;
	gb_task_sink sink = { .unit = gb_rows_unit, .ctx = &rows };
	unsigned char **u = NULL, *pb[4096];
	size_t *ul = NULL, n = 0, len = 0, i, t, kept, pk[4096], pl[4096], np = 0, skipped = 0;
	size_t round, k, checked = 0;
	gb_task_result *res[8] = { NULL };
	char *ref = NULL, *got = NULL;
	int ok;

	memset(&rows, 0, sizeof rows);
	GB_CHECK(job != NULL, "parse %s", text);
	if (job == NULL)
		return;
	again = gb_job_parse(text, strlen(text), &p);
	st = gb_job_parse(text, strlen(text), &p);
	rows.nunits = gb_job_nunits(job);
	/* the tasks in order on one thread with a recording sink (the daemon's run), then
	 * the reduce */
	GB_CHECK(gb_job_ntasks(job) <= 8, "tasks: %zu", gb_job_ntasks(job));
	for (t = 0, ok = 1; t < gb_job_ntasks(job) && t < 8 && ok; t++)
		ok = gb_job_run_task_sink(job, t, NULL, NULL, &sink, &res[t], &p) == GB_OK;
	GB_CHECK(ok, "tasks: %s", ok ? "" : p.detail);
	GB_CHECK(ok && gb_job_reduce(job, res, &ref, &len, &p) == GB_OK, "reduce");
	for (t = 0; t < 8; t++)
		gb_task_result_free(res[t]);
	GB_CHECK(rows.n >= 4, "settle tasks recorded: %zu", rows.n);
	/* the rows are gb_job_stage_run's bytes for the same tasks (a second copy, staged) */
	n = gb_job_nunits(job);
	u = calloc(n, sizeof *u);
	ul = calloc(n, sizeof *ul);
	for (i = 0, ok = u != NULL && ul != NULL; i < n && ok; i++)
		ok = gb_job_run_unit(job, i, NULL, NULL, &u[i], &ul[i], &p) == GB_OK;
	GB_CHECK(ok, "units: %s", ok ? "" : p.detail);
	if (ok)
		ok = gb_job_stage_begin(st, (const unsigned char *const *)u, ul, &p) == GB_OK;
	for (round = 0; ok && gb_job_stage_tasks(st) > 0; round++) {
		size_t m = gb_job_stage_tasks(st);

		for (k = 0; k < m && ok; k++) {
			unsigned char *b = NULL;
			size_t bl = 0;

			ok = gb_job_stage_run(st, k, &b, &bl, &p) == GB_OK;
			for (i = 0; ok && i < rows.n; i++)
				if (rows.key[i] == GB_JOB_ROUND_KEY(rows.nunits, round) + k) {
					GB_CHECK(rows.l[i] == bl && memcmp(rows.b[i], b, bl) == 0,
						 "round %zu task %zu: the recorded bytes are "
						 "gb_job_stage_run's", round, k);
					checked++;
				}
			free(b);
		}
		if (ok)
			ok = gb_job_stage_reduce(st, &p) == GB_OK;
	}
	GB_CHECK(ok && checked == rows.n, "every recorded task met in the staged rounds (%zu "
		 "of %zu): %s", checked, rows.n, ok ? "" : p.detail);
	gb_job_stage_abort(st);
	/* all rows but the last task of each round of two or more, and task 0's bytes of
	 * the second round under task 1's key (refused: that task runs) */
	for (i = 0; i < rows.n; i++) {
		int last = i + 1 == rows.n || (rows.key[i + 1] - rows.nunits) >> 20 !=
					      (rows.key[i] - rows.nunits) >> 20;
		int first = i == 0 || (rows.key[i - 1] - rows.nunits) >> 20 !=
				      (rows.key[i] - rows.nunits) >> 20;

		if (last && !first) {
			skipped++;
			continue;
		}
		pk[np] = rows.key[i];
		pb[np] = rows.b[i];
		pl[np++] = rows.l[i];
	}
	for (i = 0; i + 1 < np; i++)
		if ((pk[i] - rows.nunits) >> 20 == 1 && pk[i + 1] == pk[i] + 1) {
			pb[i + 1] = pb[i];
			pl[i + 1] = pl[i];
			break;
		}
	GB_CHECK(i + 1 < np, "a round of two tasks or more recorded");
	kept = gb_job_units_preload(again, (const unsigned char *const *)u, ul);
	GB_CHECK(kept == n, "units kept: %zu of %zu", kept, n);
	kept = gb_job_rounds_preload(again, np, pk, (const unsigned char *const *)pb, pl);
	GB_CHECK(kept == np, "rows kept: %zu of %zu", kept, np);
	GB_CHECK(gb_job_run(again, NULL, NULL, &got, &len, &p) == GB_OK, "run from the rows");
	if (ref != NULL && got != NULL) {
		gb_cut_walls(ref);
		gb_cut_walls(got);
		GB_CHECK(strcmp(ref, got) == 0, "the rounds from their records give the run's "
			 "text and counts\n  run: %.400s\n  from rows: %.400s",
			 strstr(ref, "\"cost\"") ? strstr(ref, "\"cost\"") : ref,
			 strstr(got, "\"cost\"") ? strstr(got, "\"cost\"") : got);
	}
	printf("rounds: %zu settle tasks recorded, %zu given back (%zu held back, one under "
	       "another's key)\n", rows.n, np, skipped);
	for (i = 0; i < rows.n; i++)
		free(rows.b[i]);
	for (i = 0; i < n; i++)
		free(u[i]);
	free(u);
	free(ul);
	free(ref);
	free(got);
	gb_job_free(job);
	gb_job_free(again);
	gb_job_free(st);
}

int main(void)
{
	const char *lya = gb_q("{'kind':'lyapunov','model':{'gamma':2.6},'periods':60,"
			       "'sweep':{'parameter':'gamma','from':2.6,'to':2.9,'count':11,"
			       "'mode':'fixed'}}");
	gb_problem p;
	gb_job *other = gb_job_parse(lya, strlen(lya), &p);

	GB_CHECK(other != NULL, "the other kind's job");
	/* batched: groups of 8 values (3 tasks) */
	gb_check_kind("{'kind':'bifurcation','parameter':'gamma','from':2.6,'to':3.0,"
		      "'count':19,'mode':'fixed','initial':[1,3,0],'transient_periods':30,"
		      "'sample_periods':16}", 3, other);
	/* with the exponent (scalar runs after the batch) */
	gb_check_kind("{'kind':'bifurcation','parameter':'gamma','from':2.7,'to':2.9,"
		      "'count':10,'mode':'fixed','initial':[1,3,0],'transient_periods':30,"
		      "'sample_periods':16,'lyapunov':true}", 2, other);
	gb_check_kind("{'kind':'bifurcation','parameter':'gamma','values':[2.7,2.8,2.9],"
		      "'mode':'follow','initial':[1,3,0],'transient_periods':30,"
		      "'sample_periods':16}", 1, other);
	gb_check_kind("{'kind':'lyapunov','model':{'gamma':2.6},'periods':60,"
		      "'sweep':{'parameter':'gamma','from':2.6,'to':2.9,'count':11,"
		      "'mode':'fixed'}}", 2, NULL);
	gb_check_kind("{'kind':'stability','model':{'gamma':2.7},'chart':{'gamma':"
		      "{'from':0,'to':3,'count':4},'eta':{'from':0.12,'to':0.24,'count':3}}}", 5,
		      other);
	gb_check_kind("{'kind':'simulate','model':{'gamma':2.7},'initial':[1,3,0],"
		      "'t_end':60,'output':{'max_points':8}}", 1, NULL);
	gb_check_kind("{'kind':'basin','model':{'gamma':2.9},'grid':{'x1':0,'beta':"
		      "{'from':-3.141592653589793,'to':3.141592653589793,'count':9},"
		      "'beta_dot':{'from':-3,'to':3,'count':9}},'check_cells':20}", 1, NULL);
	/* control scans: batched rows (groups of 8: 1 + 2 tasks), scalar rows (no exponent:
	 * one row a task) with a bang-bang's switching arrays, a single run with a time
	 * history */
	gb_check_kind("{'kind':'control','model':{'gamma':2.822},'initial':[0.12065719425,"
		      "0.371906306461,0.284287959965],'strategy':{'type':'constant_torque',"
		      "'t_on_periods':4},'periods':16,'transient_periods':8,'scan':{'parameter':"
		      "'value','from':0,'to':0.04,'count':10}}", 3, other);
	gb_check_kind("{'kind':'control','model':{'gamma':2.822},'initial':[0.12065719425,"
		      "0.371906306461,0.284287959965],'strategy':{'type':'bang_bang',"
		      "'t_on_periods':4},'periods':8,'transient_periods':4,'exponent':false,"
		      "'scan':{'parameter':'threshold','from':0.05,'to':0.1,'count':3}}", 4, other);
	gb_check_kind("{'kind':'control','model':{'gamma':2.822},'initial':[0.12065719425,"
		      "0.371906306461,0.284287959965],'strategy':{'type':'periodic_torque',"
		      "'amplitude':0.02,'t_on_periods':4},'periods':12,'transient_periods':6,"
		      "'output':{'max_points':16}}", 2, other);
	/* micm on a 3-D grid: 1152 cells, node images in slabs of 1024 cells (2 units),
	 * the map and the settling in the reduce */
	gb_check_kind("{'kind':'basin','model':{'gamma':2.9},'grid':{'x1':{'from':-2,"
		      "'to':2,'count':8},'beta':{'from':-3.141592653589793,'to':"
		      "3.141592653589793,'count':9},'beta_dot':{'from':-3,'to':3,'count':16}},"
		      "'check_cells':20}", 2, other);
	gb_check_staged("{'kind':'basin','model':{'gamma':2.9},'grid':{'x1':{'from':-2,"
			"'to':2,'count':8},'beta':{'from':-3.141592653589793,'to':"
			"3.141592653589793,'count':9},'beta_dot':{'from':-3,'to':3,'count':16}},"
			"'check_cells':20}");
	/* 8000 cells, 7 rounds: the image rounds' count follows the tasks' tallies */
	gb_check_rounds("{'kind':'basin','model':{'gamma':2.9},'grid':{'x1':{'from':-2,"
			"'to':2,'count':20},'beta':{'from':-3.141592653589793,'to':"
			"3.141592653589793,'count':20},'beta_dot':{'from':-3,'to':3,'count':20}},"
			"'check_cells':20}");
	gb_job_free(other);
	return gb_test_done();
}
