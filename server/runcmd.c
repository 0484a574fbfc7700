/*
 * runcmd.c: `gimbal run SPEC.json|- [--db PATH] [--no-cache] [--workers N]`: one job
 * without a daemon.
 *
 * The spec goes through the same api functions as POST /v1/jobs, so the id and the
 * result bytes are the daemon's. With a store (the default, the same file serve uses),
 * a done job is answered from it and a computed one is stored as done, so that a daemon
 * on that file later serves it as a cache hit; the store's WAL, busy timeout and
 * IMMEDIATE writes make this safe beside a running daemon. stdout gets exactly the
 * result bytes; problems go to stderr as JSON.
 *
 * The job's tasks run on N threads (the calling one included) through the daemon's task
 * scheduler (tasks.h); the reduce takes the results in task order, so the bytes do not
 * depend on N. A failing task fails the run with the first failure reported (the first
 * in task order when N is 1) and the other tasks stop.
 *
 * Progress goes to stderr while the tasks run (--progress): on a terminal a bar redrawn
 * in place five times a second (fraction, elapsed time, time left at the mean rate so
 * far), otherwise plain lines, one per tenth of the work and none in a run's first two
 * seconds, so that a quick run (and a failing one, whose problem document is always the
 * last line of stderr) prints nothing else. The fraction is the scheduler's, which never
 * goes back.
 */
#include "server/cmd.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "api/api.h"
#include "server/buf.h"
#include "server/clock.h"
#include "server/config.h"
#include "server/hash.h"
#include "server/queue.h"
#include "server/store.h"
#include "server/tasks.h"

#define GB_RUN_MAX_SPEC (64u << 20)  /* bytes of spec read at most */
#define GB_RUN_MAX_WORKERS 1024      /* threads at most */

#define GB_RUN_BAR_MS 200             /* bar redraws at most this often */
#define GB_RUN_LINES_QUIET_MS 2000     /* lines mode: nothing in a run's first 2 s */

static const char gb_run_usage[] =
	"usage: gimbal run SPEC.json|- [--db PATH] [--no-cache] [--workers N] [--progress MODE]\n"
	"       mpirun -np N gimbal run --mpi SPEC.json|- [--db PATH] [--no-cache]\n"
	"                                         [--threads K]\n"
	"  Run one job spec without a daemon and print its result JSON on stdout.\n"
	"  --db PATH        store to answer from and to write to (GIMBAL_DB, ./gimbal.db)\n"
	"  --no-cache       compute and print without touching any store\n"
	"  --workers N      threads that run the job's tasks (default: online cores)\n"
	"  --progress MODE  progress on stderr: bar (redrawn in place), lines (one per 10 %,\n"
	"                   after the first 2 s), none; default auto: bar on a terminal,\n"
	"                   lines otherwise\n"
	"  --mpi            the job's units over MPI ranks, K compute threads a rank (gimbal\n"
	"                   run --mpi --help)\n";

enum { GB_RUN_PROGRESS_NONE, GB_RUN_PROGRESS_BAR, GB_RUN_PROGRESS_LINES };

/* One job's tasks on a few threads. */
typedef struct gb_runner {
	const gb_job *job;     /* borrowed */
	gb_tasks *tasks;       /* the scheduler, with this one job */
	gb_queue *idle;        /* never fed: where idle threads wait for the scheduler;
				* closed once the job is settled, which lets them go */
	gb_status rc;          /* GB_OK once reduced */
	char *result;          /* the result text (malloc'd) when rc is GB_OK */
	size_t len;            /* its length */
	gb_problem prob;       /* why not, otherwise */
} gb_runner;

/* The sink's stage: kept by the scheduler (gb_tasks_note_get), shown by the report. */
static void gb_runner_stage(const char *stage, const char *param, double value, void *pctx)
{
	gb_tasks_stage(pctx, stage, param, value);
}

static void gb_runner_period(double period, void *pctx)
{
	gb_tasks_period(pctx, period);
}

/* gb_tasks_ops.run: one task, its problem (malloc'd) as the error. */
static int gb_runner_task(void *ctx, void *worker, size_t i, gb_tasks_progress_fn progress,
			  void *pctx, void **out, void **err)
{
	gb_runner *r = ctx;
	gb_problem scratch, *p = calloc(1, sizeof *p);
	gb_task_sink sink = { .stage = gb_runner_stage, .ctx = pctx,
			      .period = gb_runner_period };   /* the report's */
	gb_task_result *res = NULL;
	gb_status rc = gb_job_run_task_sink(r->job, i, progress, pctx, &sink, &res,
					    p != NULL ? p : &scratch);

	if (rc == GB_OK && res != NULL) {
		free(p);
		*out = res;
		return 0;
	}
	if (rc == GB_OK) {
		rc = GB_EINTERNAL;
		gb_problem_set(p != NULL ? p : &scratch, 500, "job-failed", NULL, "",
			       "task %zu gave no result", i);
	}
	*err = p;
	return (int)rc;
}

static void gb_runner_free_out(void *out)
{
	gb_task_result_free(out);
}

/* gb_tasks_ops.finish: reduce (results in task order) or keep the problem, then let
 * the threads go. */
static void gb_runner_finish(void *ctx, void *worker, const gb_tasks_outcome *o)
{
	gb_runner *r = ctx;
	gb_task_result **res = NULL;
	size_t i;

	r->rc = GB_EINTERNAL;
	if (o->end == GB_TASKS_DONE && (res = malloc(o->n * sizeof *res)) != NULL) {
		for (i = 0; i < o->n; i++)
			res[i] = o->outs[i];
		r->rc = gb_job_reduce(r->job, res, &r->result, &r->len, &r->prob);
	} else if (o->end == GB_TASKS_DONE) {
		gb_problem_set(&r->prob, 500, "out-of-memory", NULL, "", "out of memory");
	} else if (o->end == GB_TASKS_FAILED && o->err != NULL) {
		r->prob = *(const gb_problem *)o->err;
	} else {
		gb_problem_set(&r->prob, 500, "job-failed", NULL, "", "task %zu failed (its "
			       "problem was lost: out of memory)", o->failed);
	}
	free(res);
	gb_queue_close(r->idle);
}

/* gb_tasks_ops.shared_progress: the kind's. */
static int gb_runner_shared(void *ctx)
{
	return gb_job_shared_progress(((const gb_runner *)ctx)->job);
}

static const gb_tasks_ops gb_runner_ops = {
	gb_runner_task, gb_runner_free_out, free, gb_runner_finish, gb_runner_shared
};

static void gb_runner_wake(void *idle)
{
	gb_queue_wake(idle);
}

/* A thread's loop: the scheduler's work until the job is settled. */
static void *gb_runner_main(void *arg)
{
	gb_runner *r = arg;
	char id[GB_ID_LEN + 1];

	while (gb_queue_pop_or(r->idle, id, gb_tasks_ready, r->tasks) == 1)
		gb_tasks_run_one(r->tasks, NULL);
	return NULL;
}

/* The progress reporter: a thread of its own that reads the scheduler's fraction. */
typedef struct gb_runprog {
	gb_tasks *tasks;       /* borrowed: the runner's scheduler */
	int mode;              /* GB_RUN_PROGRESS_* */
	pthread_mutex_t mu;    /* guards stop */
	pthread_cond_t wake;   /* signalled to stop */
	int stop;              /* the run has ended */
	int64_t t0;            /* start, monotonic ms */
	int drawn;             /* a bar is on the terminal's line */
	int tenth;             /* lines mode: the last tenth printed */
	int64_t quiet_ms;      /* lines mode: nothing before this (GB_RUN_LINES_QUIET_MS) */
	int64_t bar_ms;        /* bar mode: redraws at most this often (GB_RUN_BAR_MS) */
} gb_runprog;

/* A non-negative whole number of ms from the environment variable name, else dflt (the
 * tests shorten the pauses so that their checks do not depend on the machine's speed). */
static int64_t gb_run_env_ms(const char *name, int64_t dflt)
{
	const char *v = getenv(name);
	char *end;
	long long x;

	if (v == NULL || v[0] < '0' || v[0] > '9')
		return dflt;
	x = strtoll(v, &end, 10);
	return (*end == '\0' && x >= 0 && x <= 3600000) ? (int64_t)x : dflt;
}

/* Seconds as "12.3 s" or "4 min 05 s". */
static void gb_run_secs(char *out, size_t n, double s)
{
	if (s < 60)
		snprintf(out, n, "%.1f s", s);
	else
		snprintf(out, n, "%d min %02d s", (int)(s / 60), (int)s % 60);
}

/* One report of fraction f at elapsed ms (final: the run ended). */
static void gb_run_report(gb_runprog *g, double f, int64_t ms, int final)
{
	char el[32], left[192] = "";
	double s = (double)ms / 1000.0;
	int k, width = 30, fill = (int)(f * width + 0.5);
	gb_tasks_note note;

	gb_run_secs(el, sizeof el, s);
	if (!final && f >= 0.01 && f < 1 && s >= 1.0) {
		char t[32];

		gb_run_secs(t, sizeof t, s * (1 - f) / f);
		snprintf(left, sizeof left, ", about %s left", t);
	}
	/* the stage the tasks report: ", sweep at gamma 2.71", ", recording at period 412.5",
	 * ", sweep at gamma 2.71, period 35.2" */
	if (!final && gb_tasks_note_get(g->tasks, "run", &note) && note.stage[0] != '\0') {
		size_t n = strlen(left);

		if (note.param[0] != '\0')
			snprintf(left + n, sizeof left - n, ", %s at %s %.6g%s", note.stage,
				 note.param, note.value, note.period >= 0 ? ", period" : "");
		else
			snprintf(left + n, sizeof left - n, ", %s%s", note.stage,
				 note.period >= 0 ? " at period" : "");
		n = strlen(left);
		if (note.period >= 0)
			snprintf(left + n, sizeof left - n, " %.1f", note.period);
	}
	if (g->mode == GB_RUN_PROGRESS_BAR) {
		fputs("\rgimbal run: [", stderr);
		for (k = 0; k < width; k++)
			fputc(k < fill ? '#' : '.', stderr);
		fprintf(stderr, "] %5.1f%%  %s%s\033[K%s", 100 * f, el, left, final ? "\n" : "");
		g->drawn = !final;
	} else {
		fprintf(stderr, "gimbal run: %3.0f%% after %s%s%s\n", 100 * f, el, left,
			final ? (f >= 1 ? ", done" : ", stopped") : "");
	}
	fflush(stderr);
}

static void *gb_runprog_main(void *arg)
{
	gb_runprog *g = arg;
	struct timespec until;
	int64_t last = -g->bar_ms, now, tick = g->bar_ms < 100 ? g->bar_ms : 100;
	double f = 0, seen;
	int stop;

	if (tick < 1)
		tick = 1;
	for (;;) {
		clock_gettime(CLOCK_REALTIME, &until);
		until.tv_nsec += (long)tick * 1000000L;
		if (until.tv_nsec >= 1000000000L) {
			until.tv_sec++;
			until.tv_nsec -= 1000000000L;
		}
		pthread_mutex_lock(&g->mu);
		if (!g->stop)
			pthread_cond_timedwait(&g->wake, &g->mu, &until);
		stop = g->stop;
		pthread_mutex_unlock(&g->mu);
		if (stop)
			break;
		if (gb_tasks_progress(g->tasks, "run", &seen) && seen > f)
			f = seen;
		now = gb_clock_ms() - g->t0;
		if (g->mode == GB_RUN_PROGRESS_BAR && now - last >= g->bar_ms) {
			gb_run_report(g, f, now, 0);
			last = now;
		} else if (g->mode == GB_RUN_PROGRESS_LINES && now >= g->quiet_ms &&
			   (int)(f * 10) > g->tenth && f < 1) {
			g->tenth = (int)(f * 10);
			gb_run_report(g, f, now, 0);
		}
	}
	return NULL;
}

/* Run job on up to workers threads, the calling one included (as gb_job_run), with
 * progress on stderr in mode. */
static gb_status gb_run_tasks(const gb_job *job, int workers, int mode, char **result,
			      size_t *len, gb_problem *p)
{
	gb_runner r = { .job = job, .rc = GB_ENOMEM };
	size_t n = gb_job_ntasks(job);
	pthread_t *threads = NULL, reporter;
	int started = 0, i, reporting = 0;
	gb_runprog g;

	gb_problem_set(&r.prob, 500, "out-of-memory", NULL, "", "out of memory");
	if ((size_t)workers > n)
		workers = (int)n;
	r.idle = gb_queue_new(1);
	r.tasks = r.idle ? gb_tasks_new(gb_runner_wake, r.idle) : NULL;
	threads = calloc((size_t)workers, sizeof *threads);
	if (r.tasks == NULL || threads == NULL ||
	    gb_tasks_add(r.tasks, "run", n, &gb_runner_ops, &r) != 0)
		goto cleanup;
	memset(&g, 0, sizeof g);
	g.tasks = r.tasks;
	g.mode = mode;
	g.t0 = gb_clock_ms();
	g.quiet_ms = gb_run_env_ms("GIMBAL_PROGRESS_QUIET_MS", GB_RUN_LINES_QUIET_MS);
	g.bar_ms = gb_run_env_ms("GIMBAL_PROGRESS_BAR_MS", GB_RUN_BAR_MS);
	pthread_mutex_init(&g.mu, NULL);
	pthread_cond_init(&g.wake, NULL);
	/* No reporter (it could not start) costs the progress only. */
	reporting = mode != GB_RUN_PROGRESS_NONE &&
		    pthread_create(&reporter, NULL, gb_runprog_main, &g) == 0;
	/* A thread that cannot start leaves its share to the others. */
	for (i = 1; i < workers; i++)
		if (pthread_create(&threads[started], NULL, gb_runner_main, &r) == 0)
			started++;
	gb_runner_main(&r);
	for (i = 0; i < started; i++)
		pthread_join(threads[i], NULL);
	if (reporting) {
		pthread_mutex_lock(&g.mu);
		g.stop = 1;
		pthread_cond_signal(&g.wake);
		pthread_mutex_unlock(&g.mu);
		pthread_join(reporter, NULL);
		/* close the bar's line, or the lines, with the end */
		if (g.drawn || (mode == GB_RUN_PROGRESS_LINES && g.tenth > 0))
			gb_run_report(&g, r.rc == GB_OK ? 1.0 : 0.0, gb_clock_ms() - g.t0, 1);
	}
	pthread_cond_destroy(&g.wake);
	pthread_mutex_destroy(&g.mu);
cleanup:
	free(threads);
	gb_tasks_free(r.tasks);
	gb_queue_free(r.idle);
	*result = r.result;
	*len = r.len;
	if (r.rc != GB_OK)
		*p = r.prob;
	return r.rc;
}

/* The value of --workers; 0, or -1 with a message. */
static int gb_run_workers(const char *s, int *workers)
{
	char *end;
	long v = strtol(s, &end, 10);

	if (s[0] < '0' || s[0] > '9' || *end != '\0' || v < 1 || v > GB_RUN_MAX_WORKERS) {
		fprintf(stderr, "gimbal run: --workers must be an integer in [1, %d], not "
			"'%s'\n", GB_RUN_MAX_WORKERS, s);
		return -1;
	}
	*workers = (int)v;
	return 0;
}

/* The value of --progress; 0, or -1 with a message. */
static int gb_run_progress_mode(const char *s, int *mode)
{
	if (strcmp(s, "bar") == 0)
		*mode = GB_RUN_PROGRESS_BAR;
	else if (strcmp(s, "lines") == 0)
		*mode = GB_RUN_PROGRESS_LINES;
	else if (strcmp(s, "none") == 0)
		*mode = GB_RUN_PROGRESS_NONE;
	else if (strcmp(s, "auto") == 0)
		*mode = -1;
	else {
		fprintf(stderr, "gimbal run: --progress is bar, lines, none or auto, not '%s'\n", s);
		return -1;
	}
	return 0;
}

/* Read all of path ("-": stdin) into b. 0, or -1 with a message on stderr. */
static int gb_run_read(const char *path, gb_buf *b)
{
	FILE *f = strcmp(path, "-") == 0 ? stdin : fopen(path, "rb");
	char chunk[65536];
	size_t n;
	int rc = 0;

	if (f == NULL) {
		fprintf(stderr, "gimbal run: cannot open %s\n", path);
		return -1;
	}
	while (rc == 0 && (n = fread(chunk, 1, sizeof chunk, f)) > 0)
		rc = gb_buf_add(b, chunk, n);
	if (rc != 0 || ferror(f)) {
		fprintf(stderr, "gimbal run: cannot read %s%s\n", path,
			rc ? " (too large or out of memory)" : "");
		rc = -1;
	}
	if (f != stdin)
		fclose(f);
	return rc;
}

/* The problem as JSON on stderr. */
static void gb_run_problem(const gb_problem *p)
{
	char *text = gb_problem_json(p, NULL);

	fprintf(stderr, "%s\n", text ? text : p->detail);
	free(text);
}

/* Print the result bytes; 0, or 1 when stdout fails. */
static int gb_run_print(const char *bytes, size_t len)
{
	if (fwrite(bytes, 1, len, stdout) != len || fflush(stdout) != 0) {
		fprintf(stderr, "gimbal run: cannot write the result\n");
		return 1;
	}
	return 0;
}

int gb_run_main(int argc, char **argv)
{
	const char *spec = NULL, *db = gb_config_db_default();
	char id[GB_ID_LEN + 1], err[512], started[GB_TIME_LEN], *result = NULL;
	long cores = sysconf(_SC_NPROCESSORS_ONLN);
	int no_cache = 0, rc = 2, a, workers, progress = -1;
	gb_store *store = NULL;
	gb_job *job = NULL;
	gb_problem p;
	gb_state st;
	size_t len;
	gb_buf text;

	for (a = 0; a < argc; a++)
		if (strcmp(argv[a], "--mpi") == 0)
			return gb_mpi_main(argc, argv);
	gb_buf_init(&text, GB_RUN_MAX_SPEC);
	memset(&p, 0, sizeof p);
	workers = cores < 1 ? 1 : cores > GB_RUN_MAX_WORKERS ? GB_RUN_MAX_WORKERS : (int)cores;
	for (a = 0; a < argc; a++) {
		if (strcmp(argv[a], "--help") == 0 || strcmp(argv[a], "-h") == 0) {
			fputs(gb_run_usage, stdout);
			return 0;
		} else if (strcmp(argv[a], "--no-cache") == 0) {
			no_cache = 1;
		} else if (strcmp(argv[a], "--db") == 0 && a + 1 < argc) {
			db = argv[++a];
		} else if (strncmp(argv[a], "--db=", 5) == 0) {
			db = argv[a] + 5;
		} else if (strcmp(argv[a], "--workers") == 0 && a + 1 < argc) {
			if (gb_run_workers(argv[++a], &workers) != 0)
				return 2;
		} else if (strncmp(argv[a], "--workers=", 10) == 0) {
			if (gb_run_workers(argv[a] + 10, &workers) != 0)
				return 2;
		} else if (strcmp(argv[a], "--progress") == 0 && a + 1 < argc) {
			if (gb_run_progress_mode(argv[++a], &progress) != 0)
				return 2;
		} else if (strncmp(argv[a], "--progress=", 11) == 0) {
			if (gb_run_progress_mode(argv[a] + 11, &progress) != 0)
				return 2;
		} else if (spec == NULL && (argv[a][0] != '-' || strcmp(argv[a], "-") == 0)) {
			spec = argv[a];
		} else {
			fprintf(stderr, "gimbal run: unexpected argument '%s'\n%s", argv[a],
				gb_run_usage);
			return 2;
		}
	}
	if (spec == NULL || db[0] == '\0') {
		fputs(gb_run_usage, stderr);
		return 2;
	}
	if (gb_run_read(spec, &text) != 0) {
		rc = 1;
		goto done;
	}
	job = gb_job_parse_ex(text.data ? text.data : "", text.len,
			      no_cache ? NULL : gb_store_lookup_done, (void *)db, &p);
	if (job == NULL) {
		gb_run_problem(&p);
		goto done;
	}
	rc = 1;
	if (!no_cache) {
		store = gb_store_new(db, err, sizeof err);
		if (store == NULL || gb_job_id_get(job, id) != 0) {
			fprintf(stderr, "gimbal run: %s (--no-cache runs without a store)\n",
				store ? "cannot compute the job id" : err);
			goto done;
		}
		if (gb_store_result(store, id, &st, &result, &len) == GB_STORE_OK &&
		    st == GB_STATE_DONE) {
			rc = gb_run_print(result, len);
			goto done;
		}
		free(result);
		result = NULL;
	}
	gb_clock_rfc3339(started);
	if (progress < 0) {
		const char *term = getenv("TERM");

		progress = isatty(STDERR_FILENO) && !(term && strcmp(term, "dumb") == 0) ?
			   GB_RUN_PROGRESS_BAR : GB_RUN_PROGRESS_LINES;
	}
	if (gb_run_tasks(job, workers, progress, &result, &len, &p) != GB_OK) {
		gb_run_problem(&p);
		goto done;
	}
	if (store != NULL && gb_store_put_done(store, id, gb_job_kind(job),
					       gb_job_canonical(job), gb_job_canonical_len(job),
					       started, result, len) != GB_STORE_OK)
		fprintf(stderr, "gimbal run: warning: the result was not stored: %s\n",
			gb_store_errmsg(store));
	/* A daemon on the same store may have finished the job first; its bytes stand, and
	 * the output must be what the result endpoint serves. */
	if (store != NULL) {
		char *stored = NULL;
		size_t stored_len = 0;

		if (gb_store_result(store, id, &st, &stored, &stored_len) == GB_STORE_OK &&
		    st == GB_STATE_DONE) {
			free(result);
			result = stored;
			len = stored_len;
		} else {
			free(stored);
		}
	}
	rc = gb_run_print(result, len);
done:
	free(result);
	gb_job_free(job);
	gb_store_free(store);
	gb_buf_clear(&text);
	return rc;
}
