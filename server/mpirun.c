/*
 * mpirun.c: `mpirun -np N gimbal run --mpi SPEC.json|- [--db PATH] [--no-cache]`: one
 * job's units (api.h gb_job_nunits: a sweep's value groups, a chart's rows, a basin
 * grid's node images in slabs; one unit for a kind whose tasks share memory) over N MPI
 * ranks, with the bytes of `gimbal run`. A micm basin job's reduce is staged (api.h
 * gb_job_stage_*): the map on every rank, each settling round's tasks over the ranks like
 * the units (below), the check and the fractal measures on rank 0.
 *
 * Roles. Rank 0 reads the spec, parses it (resolving from_job against its store) and
 * broadcasts the canonical text, which every other rank parses to the same job. Every
 * rank runs K compute threads (--threads; by default its cores, gb_mpi_threads) and
 * its main thread alone calls MPI (MPI_THREAD_FUNNELED). Rank 0 is the master: its main
 * thread hands out unit indices one at a time, on request (dynamic master/worker: a slow
 * unit holds up only the thread running it), to its own idle threads and in answer to
 * the other ranks' requests; a worker rank's main thread keeps one request out for each
 * idle thread of its own (a unit's bytes go back with the next request) and gives each
 * answer to an idle thread, so the messages need no thread of their own and the master
 * needs no count of threads but the requests to answer with STOP (gathered at the
 * start). Both main threads sleep between messages (MPI_Iprobe, then a wait for a
 * thread's output of 20 us doubling to 1 ms, never a busy MPI wait that would take a
 * core from the compute threads; a dispatch costs a message round trip, `gimbal bench
 * mpi` measures it).
 *
 * A staged reduce (gb_mpi_stage_master, gb_mpi_stage_worker). After the units rank 0
 * broadcasts whether the settling follows, then every unit's bytes; each rank begins the
 * staged reduce (the map on its own copy of the grid: the same bits on every rank), rank
 * 0 broadcasting that its own began. Round by round every rank knows the round's task
 * count from its own copy; rank 0 hands the tasks out as it does units (to every
 * rank's threads: gb_basin_settle_task runs a round's tasks in parallel), records each
 * (store rows GB_JOB_ROUND_KEY(units, round) + k, as the daemon's), broadcasts
 * whether the round succeeded and then every task's bytes; each rank loads them all (a
 * task it ran itself too: that changes nothing) and runs the round's reduce, so all hold
 * the same grid for the next round. Each rank holding its grid (25 bytes a cell of
 * slabs once, then 2 bytes a settled cell a round) is less traffic than broadcasting the
 * labels fixed for each round (2 bytes a cell of the grid a round), and keeps the reduce
 * code of one process. A rank whose copy fails to load what rank 0's loaded aborts the
 * run (the copies would differ).
 *
 * Identical bytes at any N. A unit's output depends on the spec and its index only
 * (api.h); the master keeps every unit's bytes and reduces them in unit order with
 * gb_job_reduce_units, the reduce of the daemon and of `gimbal run`: no reduction across
 * ranks, no order of arrival in the numbers. Only the cost block differs (the units'
 * own wall times).
 *
 * Restart. Each finished unit is a row of rank 0's store (the daemon's SQLite file, table
 * tasks: job id, unit, SHA-256 of the bytes, the bytes), committed before the next unit
 * is handed out, so a run killed midway and started again loads the rows whose hash
 * matches their bytes and runs only the others; the bytes are the same because a unit's
 * bytes do not depend on when it ran. The result is stored as a done job (gb_store_put_done,
 * as `gimbal run`), which a daemon on the same file then serves, and the rows go. A job
 * already done in the store is printed from it at once. --no-cache: no store, no restart.
 *
 * Failures. A failing unit fails the run with its problem (JSON on stderr, exit 1) once
 * the units in flight have come back (their rows are kept), and the job's row in the
 * store is written failed with that problem, as the daemon writes a failed job
 * (gb_store_put_failed: a row the daemon runs is left to it). A lost
 * rank: mpirun ends the other ranks with SIGTERM; rank 0 then says on stderr how many
 * units are recorded and that the same command goes on from there, writes the row failed
 * (500 job-failed saying so) when the signal comes in the master's loop (signals are
 * blocked in the compute threads, so the loop sees a flag within its 1 ms backoff), and
 * exits (SIGINT and SIGTERM from a user, or from the daemon's launcher cancelling, end the
 * run the same way: every thread's unit is cut short at once (the process exits), the
 * rows already committed stay; a settling round's loop the same, its row saying which
 * round). Outside those loops (the
 * map, a round's loads and reduce, the check) the handler exits at once, and mpirun may
 * also SIGKILL rank 0 there without a SIGTERM. The same command started again turns the
 * failed row into done. Progress goes to stderr as units finish (at most twice a second,
 * and the last).
 *
 * The job's row while the run lives (store.h "Owned rows"). Rank 0 takes the row before
 * the units (gb_mpi_store_own: `running`, owner "mpi pid P on HOST" with its process start
 * time, after a lost owner's row was turned failed), and a thread of its own (its own
 * store connection, a 1 s busy timeout, signals blocked) refreshes the heartbeat every
 * GB_STORE_HEARTBEAT_MS and writes the progress (units done / units, below 1 until the
 * result) at most twice a second as units finish, through the staged reduce too; it
 * stops at rank 0's end (gb_mpi_store_release, which also writes failed a row still
 * owned, as when the store failed). The result (gb_store_put_done) and a failure
 * (gb_store_put_failed with the owner) end the row and clear the owner. A rank 0 that
 * dies without a word (SIGKILL, MPI_Abort, the handler's exit outside the loops) leaves
 * the row owned by a process that is gone: the next reader (a daemon's GET, list, POST,
 * start-up; the next run here) writes it failed, "lost", with what is recorded. So a
 * daemon on the store shows a live run as running (never failed), does not requeue it on
 * a POST of the same spec, and answers a DELETE with 409. A row another live run owns
 * refuses this run (exit 1); a row the daemon runs itself (its launcher's run: running,
 * no owner) is left to the daemon, as before.
 *
 * Without MPI at build time (no ompi-c / mpicc) `--mpi` says so and exits 2.
 */
#define _GNU_SOURCE 1   /* sched_getaffinity, CPU_COUNT */
#include "server/cmd.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef GB_HAVE_MPI

int gb_mpi_main(int argc, char **argv)
{
	(void)argc;
	(void)argv;
	fprintf(stderr, "gimbal run: --mpi: this gimbal was built without MPI (install Open "
		"MPI: apt-get install openmpi-bin libopenmpi-dev, or deploy/install-deps.sh, "
		"and build again)\n");
	return 2;
}

int gb_mpi_available(void)
{
	return 0;
}

#else

#include <errno.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <stdint.h>
#include <time.h>
#include <unistd.h>

#include <mpi.h>

#include "api/api.h"
#include "server/buf.h"
#include "server/clock.h"
#include "server/config.h"
#include "server/hash.h"
#include "server/store.h"

#define GB_MPI_MAX_SPEC (64u << 20)   /* bytes of spec read at most */
#define GB_MPI_MAX_THREADS 1024     /* --threads at most (a thread index in a message) */

enum { GB_TAG_READY = 1, GB_TAG_RESULT, GB_TAG_FAIL, GB_TAG_TASK, GB_TAG_STOP };

static const char gb_mpi_usage[] =
	"usage: mpirun -np N gimbal run --mpi SPEC.json|- [--db PATH] [--no-cache]\n"
	"                                  [--threads K] [--empty-units K]\n"
	"  Run one job's units over N MPI ranks (rank 0 hands them out and reduces) and print\n"
	"  the result JSON on stdout: the bytes of `gimbal run` (the cost block aside).\n"
	"  --db PATH       rank 0's store (GIMBAL_DB, ./gimbal.db): finished units are\n"
	"                  recorded there, a killed run started again redoes only the rest,\n"
	"                  and the result is stored as a done job\n"
	"  --no-cache      no store (no restart records)\n"
	"  --threads K     compute threads of each rank, each taking units (and a basin\n"
	"                  job's settle tasks) on its own; default: the cores the rank may\n"
	"                  use (its CPU affinity) shared among the ranks of its node that may\n"
	"                  use them, at least 1. mpirun binds a rank to one core at -np 1\n"
	"                  and 2: give it more with --bind-to none or --map-by slot:PE=K\n"
	"  --empty-units K no job: K empty units, to measure the master's dispatch rate\n"
	"                  (prints {\"ranks\",\"units\",\"seconds\",\"units_per_second\"})\n";

int gb_mpi_available(void)
{
	return 1;
}

/* ---- signals ------------------------------------------------------------------------ */

static volatile sig_atomic_t gb_mpi_recorded;   /* units recorded in the store (rank 0) */
static volatile sig_atomic_t gb_mpi_total;      /* units of the job */
static volatile sig_atomic_t gb_mpi_is_master;
static volatile sig_atomic_t gb_mpi_has_store;
static volatile sig_atomic_t gb_mpi_in_loop;    /* the master's loop runs: it stops */
static volatile sig_atomic_t gb_mpi_stop_sig;   /* ... on this signal (0: none) */

/* Decimal of v into buf (async-signal-safe); returns its length. */
static size_t gb_mpi_itoa(long v, char *buf)
{
	char t[24];
	size_t n = 0, i;

	if (v < 0)
		v = 0;
	do {
		t[n++] = (char)('0' + v % 10);
		v /= 10;
	} while (v > 0 && n < sizeof t);
	for (i = 0; i < n; i++)
		buf[i] = t[n - 1 - i];
	return n;
}

static void gb_mpi_put(char *buf, size_t *n, const char *s)
{
	while (*s && *n < 510)
		buf[(*n)++] = *s++;
}

/* SIGTERM (mpirun after a lost rank, a launcher cancelling) or SIGINT: say where the run
 * stands and go; the store's committed rows are the restart point. While the master's
 * loop runs with a store (the signals are blocked in the compute threads), the loop
 * stops instead and writes the job's row as failed first (gb_mpi_stopped). */
static void gb_mpi_on_signal(int sig)
{
	char buf[512];
	size_t n = 0;

	if (gb_mpi_is_master && gb_mpi_in_loop && gb_mpi_has_store && !gb_mpi_stop_sig) {
		gb_mpi_stop_sig = sig;
		return;
	}
	if (gb_mpi_is_master) {
		gb_mpi_put(buf, &n, "gimbal run --mpi: stopped by signal ");
		n += gb_mpi_itoa(sig, buf + n);
		gb_mpi_put(buf, &n, " (mpirun ends every rank when one is lost, or the run was "
			   "cancelled): ");
		n += gb_mpi_itoa(gb_mpi_recorded, buf + n);
		gb_mpi_put(buf, &n, " of ");
		n += gb_mpi_itoa(gb_mpi_total, buf + n);
		gb_mpi_put(buf, &n, gb_mpi_has_store
			   ? " units recorded in the store; the same command runs the rest\n"
			   : " units done, none recorded (--no-cache)\n");
		if (write(2, buf, n) < 0)
			n = 0;
	}
	_exit(128 + sig);
}

/* ---- the job's row, owned while the run lives (store.h "Owned rows") ---------------- */

static gb_owner gb_mpi_owner;     /* rank 0 as the owner of the job's row */
static int gb_mpi_owned;          /* 1 while rank 0 has taken the row */

/* Rank 0's heartbeat thread: its own connection to the store, the row's heartbeat and
 * progress every GB_STORE_HEARTBEAT_MS, and at most twice a second as units finish. */
static struct {
	pthread_mutex_t mu;
	pthread_cond_t cv;
	pthread_t th;
	int started, stop, dirty;
	double progress;
	char db[4096];
	char id[GB_ID_LEN + 1];
} gb_mpi_hb;

/* The progress to record: the fraction of units done, below 1 until the result. */
static void gb_mpi_hb_note(double progress)
{
	if (!gb_mpi_hb.started)
		return;
	pthread_mutex_lock(&gb_mpi_hb.mu);
	gb_mpi_hb.progress = progress < 0.99 ? progress : 0.99;
	gb_mpi_hb.dirty = 1;
	pthread_cond_signal(&gb_mpi_hb.cv);
	pthread_mutex_unlock(&gb_mpi_hb.mu);
}

static double gb_mpi_hb_clock(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_REALTIME, &ts);   /* the clock of pthread_cond_timedwait */
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void *gb_mpi_hb_main(void *arg)
{
	char err[256];
	gb_store *store = gb_store_new(gb_mpi_hb.db, err, sizeof err);
	int said_busy = 0, said_lost = 0;
	double last = gb_mpi_hb_clock();   /* gb_store_own wrote the first beat */

	(void)arg;
	if (store == NULL)
		fprintf(stderr, "gimbal run --mpi: warning: no heartbeat (%s): a daemon on "
			"another host takes the run for lost after %d s\n", err,
			GB_STORE_STALE_MS / 1000);
	/* a short wait for another writer: the next beat is a few seconds away, and the
	 * thread stops within the wait */
	gb_store_set_busy_ms(store, 1000);
	pthread_mutex_lock(&gb_mpi_hb.mu);
	while (!gb_mpi_hb.stop && store != NULL) {
		double due = last + (gb_mpi_hb.dirty ? 0.5 : GB_STORE_HEARTBEAT_MS / 1000.0);
		double progress;
		int rc;

		if (gb_mpi_hb_clock() < due) {
			struct timespec ts;

			ts.tv_sec = (time_t)due;
			ts.tv_nsec = (long)((due - (double)ts.tv_sec) * 1e9);
			pthread_cond_timedwait(&gb_mpi_hb.cv, &gb_mpi_hb.mu, &ts);
			continue;   /* stopped, progress noted, or due: look again */
		}
		progress = gb_mpi_hb.progress;
		gb_mpi_hb.dirty = 0;
		pthread_mutex_unlock(&gb_mpi_hb.mu);
		rc = gb_store_heartbeat(store, gb_mpi_hb.id, &gb_mpi_owner, progress);
		if (rc == GB_STORE_ERROR && !said_busy++)
			fprintf(stderr, "gimbal run --mpi: warning: a heartbeat was not written "
				"(%s); trying again\n", gb_store_errmsg(store));
		if (rc == GB_STORE_NONE && !said_lost++)
			fprintf(stderr, "gimbal run --mpi: warning: the job's row is no longer "
				"this run's (it was taken for lost, or requeued); the result still "
				"replaces it\n");
		if (rc == GB_STORE_OK)
			said_busy = 0;
		last = gb_mpi_hb_clock();
		pthread_mutex_lock(&gb_mpi_hb.mu);
	}
	pthread_mutex_unlock(&gb_mpi_hb.mu);
	gb_store_free(store);
	return NULL;
}

/* Start the heartbeat of the row id owns on the store at db (signals blocked in it). */
static void gb_mpi_hb_start(const char *db, const char *id)
{
	sigset_t sigs, old;

	pthread_mutex_init(&gb_mpi_hb.mu, NULL);
	pthread_cond_init(&gb_mpi_hb.cv, NULL);
	snprintf(gb_mpi_hb.db, sizeof gb_mpi_hb.db, "%s", db);
	snprintf(gb_mpi_hb.id, sizeof gb_mpi_hb.id, "%s", id);
	sigemptyset(&sigs);
	sigaddset(&sigs, SIGTERM);
	sigaddset(&sigs, SIGINT);
	pthread_sigmask(SIG_BLOCK, &sigs, &old);
	gb_mpi_hb.started = pthread_create(&gb_mpi_hb.th, NULL, gb_mpi_hb_main, NULL) == 0;
	pthread_sigmask(SIG_SETMASK, &old, NULL);
	if (!gb_mpi_hb.started)
		fprintf(stderr, "gimbal run --mpi: warning: no heartbeat thread: a daemon on "
			"another host takes the run for lost after %d s\n",
			GB_STORE_STALE_MS / 1000);
}

static void gb_mpi_hb_stop(void)
{
	if (!gb_mpi_hb.started)
		return;
	pthread_mutex_lock(&gb_mpi_hb.mu);
	gb_mpi_hb.stop = 1;
	pthread_cond_signal(&gb_mpi_hb.cv);
	pthread_mutex_unlock(&gb_mpi_hb.mu);
	pthread_join(gb_mpi_hb.th, NULL);
	gb_mpi_hb.started = 0;
}

/*
 * Rank 0 takes the job's row (after turning a lost owner's row failed): running, owned
 * by "mpi pid P on HOST", with the heartbeat. 0 to run (owning the row, or not when a
 * daemon runs the job itself: this may be its launcher's run; or without the row on a
 * store error, said), 1 when another live run owns it or it is done meanwhile (said;
 * *rc the exit status).
 */
static int gb_mpi_store_own(gb_store *store, const char *db, const gb_job *job,
			    const char *id, const char *started, int *rc)
{
	gb_row holder;
	int got;

	if (gb_owner_self(&gb_mpi_owner, "mpi") != 0) {
		fprintf(stderr, "gimbal run --mpi: warning: no hostname: the job's row is not "
			"marked as this run's\n");
		return 0;
	}
	got = gb_store_own(store, id, gb_job_kind(job), gb_job_canonical(job),
			   gb_job_canonical_len(job), started, &gb_mpi_owner, &holder);
	if (got == GB_STORE_ERROR) {
		fprintf(stderr, "gimbal run --mpi: warning: the job's row is not marked as this "
			"run's: %s\n", gb_store_errmsg(store));
		return 0;
	}
	if (got == GB_STORE_OK) {
		gb_mpi_owned = 1;
		gb_mpi_hb_start(db, id);
		return 0;
	}
	*rc = 1;
	if (holder.state == GB_STATE_RUNNING && holder.owner[0] == '\0') {
		gb_row_clear(&holder);
		return 0;   /* a daemon's: its worker or its launcher writes the row's end */
	}
	if (holder.state == GB_STATE_DONE)
		fprintf(stderr, "gimbal run --mpi: the job was done meanwhile; its result is in "
			"the store (`gimbal run` prints it)\n");
	else
		fprintf(stderr, "gimbal run --mpi: the job is being run by %s (heartbeat %s): "
			"not run twice; wait for its result, or stop that run and start this "
			"again\n", holder.owner, holder.heartbeat_at);
	gb_row_clear(&holder);
	return 1;
}

/* At rank 0's end: a row still this run's (an exit without the row's end written, as
 * when the store failed) becomes failed, saying so; then the heartbeat stops. */
static void gb_mpi_store_release(gb_store *store, const gb_job *job, const char *id,
				 const char *started, int rc)
{
	char instance[16 + GB_ID_LEN], *error;
	gb_problem p;

	gb_mpi_hb_stop();
	if (!gb_mpi_owned || store == NULL)
		return;
	gb_mpi_owned = 0;
	if (gb_store_heartbeat(store, id, &gb_mpi_owner, gb_mpi_hb.progress) != GB_STORE_OK)
		return;   /* ended already (done, failed), or not ours any more */
	gb_problem_set(&p, 500, "job-failed", NULL, "", "the MPI run (%s) ended with exit "
		       "status %d without writing the job's end; its stderr says why; the same "
		       "command goes on from what is recorded in the store", gb_mpi_owner.name,
		       rc);
	snprintf(instance, sizeof instance, "/v1/jobs/%s", id);
	error = gb_problem_json(&p, instance);
	if (error != NULL)
		gb_store_put_failed(store, id, gb_job_kind(job), gb_job_canonical(job),
				    gb_job_canonical_len(job), started, error,
				    gb_mpi_hb.progress, &gb_mpi_owner);
	free(error);
}

/* ---- the master's bookkeeping -------------------------------------------------------- */

/* Store rows of a staged reduce's round r (api.h gb_job_stage_*): after the n units,
 * 2^20 a round (a round has at most 1e8 / 512 tasks). */
#define GB_MPI_ROUND_KEY(n, r) GB_JOB_ROUND_KEY(n, r)   /* the daemon's keys (api.h) */

/* A recorded row past the units (a settle task of some round), kept until its round. */
typedef struct gb_mpi_row {
	size_t key;
	unsigned char *bytes;       /* malloc'd */
	size_t len;
} gb_mpi_row;

typedef struct gb_mpi_run {
	const gb_job *job;
	size_t n;                   /* units */
	unsigned char **bytes;      /* [n] unit outputs (malloc'd), NULL until done */
	size_t *lens;
	size_t *todo;               /* units without output, in order */
	size_t ntodo, next;         /* ... and the next to hand out */
	size_t done;                /* units with output */
	size_t from_store;          /* of them, loaded at the start */
	gb_store *store;            /* NULL with --no-cache */
	char id[GB_ID_LEN + 1];
	int empty;                  /* --empty-units: no job, empty outputs */
	int failed;                 /* a unit failed: hand out no more */
	size_t failed_unit;
	gb_problem prob;            /* its problem */
	double t0, t_print;         /* start, last progress line */
	int ranks;
	int slots;                  /* the other ranks' compute threads: their requests */
	const int *first;           /* [ranks + 1]: rank i's threads are first[i] .. */
	size_t *ran;                /* [first[ranks]]: units (or tasks) each thread ran; the
				     * units' run: [2 first[ranks]], the tasks' counts after */
	int stage;                  /* 0: the job's units; 1: a settling round's tasks */
	size_t round;               /* stage 1: which round */
	size_t key0;                /* store row of item 0 (units: 0; round r's tasks:
				     * GB_MPI_ROUND_KEY(nunits, r)) */
	gb_mpi_row *rows;           /* recorded rows past the units (settle tasks of every
				     * round), loaded at the start, by key */
	size_t nrows, caprows;
} gb_mpi_run;

static double gb_mpi_now(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void gb_mpi_progress(gb_mpi_run *r, int last)
{
	double t = gb_mpi_now();

	if (r->empty || (!last && t - r->t_print < 0.5))
		return;
	r->t_print = t;
	gb_mpi_hb_note(r->stage ? 1 : (double)r->done / (double)r->n);
	if (r->stage) {
		fprintf(stderr, "gimbal run --mpi: settling round %zu: %zu/%zu tasks done (%zu "
			"from the store), %d ranks, %d threads, %.1f s\n", r->round + 1,
			r->done, r->n, r->from_store, r->ranks, r->first[r->ranks], t - r->t0);
		return;
	}
	fprintf(stderr, "gimbal run --mpi: %zu/%zu units done (%zu from the store), %d ranks, "
		"%d threads, %.1f s\n", r->done, r->n, r->from_store, r->ranks,
		r->first[r->ranks], t - r->t0);
}

/* How the units (what: or a staged reduce's settle tasks) run here went over the compute
 * threads (ran[t] each), on stderr. */
static void gb_mpi_spread(const gb_mpi_run *r, const size_t *ran, const char *what)
{
	int t, nt = r->first[r->ranks], used = 0;
	size_t lo = SIZE_MAX, hi = 0, tot = 0;

	for (t = 0; t < nt; t++) {
		tot += ran[t];
		used += ran[t] > 0;
		lo = ran[t] < lo ? ran[t] : lo;
		hi = ran[t] > hi ? ran[t] : hi;
	}
	if (tot == 0 || r->empty)
		return;
	fprintf(stderr, "gimbal run --mpi: %zu %s ran on %d of the %d compute threads of the %d "
		"ranks (%zu to %zu a thread)\n", tot, what, used, nt, r->ranks, lo, hi);
}

/* A unit's bytes arrived: record (store row first, so that a kill after this point
 * never loses it), keep. 0, or -1 when the store fails (the run stops). */
static int gb_mpi_accept(gb_mpi_run *r, size_t u, unsigned char *bytes, size_t len)
{
	if (u >= r->n || r->bytes[u] != NULL) {
		free(bytes);
		return 0;   /* never handed out twice; ignore */
	}
	if (r->store != NULL && !r->empty) {
		if (gb_store_task_record(r->store, r->id, r->key0 + u, bytes, len) !=
		    GB_STORE_OK) {
			fprintf(stderr, "gimbal run --mpi: cannot record %s %zu: %s\n",
				r->stage ? "settle task" : "unit", u, gb_store_errmsg(r->store));
			free(bytes);
			return -1;
		}
		if (!r->stage)
			gb_mpi_recorded = (sig_atomic_t)(r->done + 1);
	}
	r->bytes[u] = bytes != NULL ? bytes : malloc(1);
	r->lens[u] = len;
	r->done++;
	gb_mpi_progress(r, r->done == r->n);
	return 0;
}

static void gb_mpi_fail(gb_mpi_run *r, size_t u, const gb_problem *p)
{
	if (r->failed && r->failed_unit <= u)
		return;     /* the first in unit order stands */
	r->failed = 1;
	r->failed_unit = u;
	r->prob = *p;
}

/* The next unit to hand out, or SIZE_MAX. */
static size_t gb_mpi_take(gb_mpi_run *r)
{
	if (r->failed || r->next >= r->ntodo)
		return SIZE_MAX;
	return r->todo[r->next++];
}

/* Store rows of an earlier run of this job whose hash holds. */
static int gb_mpi_load_one(size_t task, const char *hash, const void *bytes, size_t len,
			   void *ctx)
{
	gb_mpi_run *r = ctx;
	char h[GB_ID_LEN + 1];

	if (task >= r->n) {   /* a settle task of a staged reduce: kept for its round */
		gb_mpi_row *row;

		if (gb_hash_bytes(bytes, len, h) != 0 || strcmp(h, hash) != 0)
			return 0;
		if (r->nrows == r->caprows) {
			size_t cap = r->caprows ? 2 * r->caprows : 64;
			gb_mpi_row *t = realloc(r->rows, cap * sizeof *t);

			if (t == NULL)
				return 1;
			r->rows = t;
			r->caprows = cap;
		}
		row = &r->rows[r->nrows];
		row->bytes = malloc(len ? len : 1);
		if (row->bytes == NULL)
			return 1;
		memcpy(row->bytes, bytes, len);
		row->key = task;
		row->len = len;
		r->nrows++;   /* in task order: sorted by key */
		return 0;
	}
	if (r->bytes[task] != NULL)
		return 0;
	if (gb_hash_bytes(bytes, len, h) != 0 || strcmp(h, hash) != 0) {
		fprintf(stderr, "gimbal run --mpi: the record of unit %zu does not match its "
			"hash; running it again\n", task);
		return 0;
	}
	r->bytes[task] = malloc(len ? len : 1);
	if (r->bytes[task] == NULL)
		return 1;
	memcpy(r->bytes[task], bytes, len);
	r->lens[task] = len;
	r->done++;
	r->from_store++;
	return 0;
}

/* ---- a rank's compute threads ------------------------------------------------------------ */

/*
 * Every rank runs K compute threads (--threads, default gb_mpi_threads_default); its main
 * thread alone calls MPI (MPI_THREAD_FUNNELED is all it needs) and hands each idle thread
 * a unit: on rank 0 from the master's list, on a worker rank from the master's answer to
 * one request per idle thread (a result is the next request). A thread's slot goes idle
 * -> busy (a unit given) -> ready (its output waiting) -> idle (taken by the main thread).
 */
enum { GB_SLOT_IDLE, GB_SLOT_BUSY, GB_SLOT_READY };

typedef struct gb_mpi_pool gb_mpi_pool;

typedef struct gb_mpi_slot {
	gb_mpi_pool *pool;
	pthread_t th;
	pthread_cond_t cv;          /* to the thread: a unit given, or stop */
	int ix;                     /* the thread's index on its rank */
	int state;                  /* GB_SLOT_* */
	size_t unit;                /* the unit given */
	unsigned char *bytes;       /* ready: its output (malloc'd), or NULL */
	size_t len;
	gb_status rc;               /* ready: GB_OK, or the unit failed with prob */
	gb_problem prob;
} gb_mpi_slot;

struct gb_mpi_pool {
	pthread_mutex_t mu;         /* guards every slot and the fields below */
	pthread_cond_t ready;       /* to the main thread: a slot is ready */
	const gb_job *job;
	int empty;                  /* --empty-units: run nothing */
	int stage;                  /* 1: the units are a settling round's tasks */
	int stop;                   /* the threads end */
	int k;                      /* threads started */
	int nready;                 /* slots ready */
	gb_mpi_slot *slot;          /* [k] */
};

/* What a ready slot held, taken by the main thread. */
typedef struct gb_mpi_out {
	size_t unit;
	int thread;
	unsigned char *bytes;       /* malloc'd, the taker's */
	size_t len;
	gb_status rc;
	gb_problem prob;
} gb_mpi_out;

static void *gb_mpi_slot_main(void *arg)
{
	gb_mpi_slot *s = arg;
	gb_mpi_pool *l = s->pool;

	pthread_mutex_lock(&l->mu);
	for (;;) {
		unsigned char *bytes = NULL;
		size_t u, len = 0;
		gb_problem p;
		gb_status rc = GB_OK;
		int stage;

		while (!l->stop && s->state != GB_SLOT_BUSY)
			pthread_cond_wait(&s->cv, &l->mu);
		if (l->stop)
			break;
		u = s->unit;
		stage = l->stage;
		pthread_mutex_unlock(&l->mu);
		memset(&p, 0, sizeof p);
		if (stage)
			rc = gb_job_stage_run(l->job, u, &bytes, &len, &p);
		else if (!l->empty)
			rc = gb_job_run_unit(l->job, u, NULL, NULL, &bytes, &len, &p);
		pthread_mutex_lock(&l->mu);
		s->bytes = bytes;
		s->len = len;
		s->rc = rc;
		s->prob = p;
		s->state = GB_SLOT_READY;
		l->nready++;
		pthread_cond_signal(&l->ready);
	}
	pthread_mutex_unlock(&l->mu);
	return NULL;
}

/* Stop and join the threads started (harmless on a zeroed pool). */
static void gb_mpi_pool_stop(gb_mpi_pool *l)
{
	int i;

	if (l->slot == NULL)
		return;
	pthread_mutex_lock(&l->mu);
	l->stop = 1;
	for (i = 0; i < l->k; i++)
		pthread_cond_signal(&l->slot[i].cv);
	pthread_mutex_unlock(&l->mu);
	for (i = 0; i < l->k; i++) {
		pthread_join(l->slot[i].th, NULL);
		pthread_cond_destroy(&l->slot[i].cv);
		free(l->slot[i].bytes);
	}
	free(l->slot);
	l->slot = NULL;
	pthread_cond_destroy(&l->ready);
	pthread_mutex_destroy(&l->mu);
}

/*
 * K compute threads for job (empty: run nothing), started with SIGTERM and SIGINT
 * blocked (they go to the main thread, whose loop stops on them). 0, or -1 (said on
 * stderr) when not one started; fewer than K may start (l->k says how many).
 */
static int gb_mpi_pool_start(gb_mpi_pool *l, const gb_job *job, int empty, int k)
{
	sigset_t sigs, old;
	int i;

	memset(l, 0, sizeof *l);
	l->job = job;
	l->empty = empty;
	l->slot = calloc((size_t)k, sizeof *l->slot);
	if (l->slot == NULL) {
		fprintf(stderr, "gimbal run --mpi: out of memory\n");
		return -1;
	}
	pthread_mutex_init(&l->mu, NULL);
	pthread_cond_init(&l->ready, NULL);
	sigemptyset(&sigs);
	sigaddset(&sigs, SIGTERM);
	sigaddset(&sigs, SIGINT);
	pthread_sigmask(SIG_BLOCK, &sigs, &old);
	for (i = 0; i < k; i++) {
		gb_mpi_slot *s = &l->slot[i];

		s->pool = l;
		s->ix = i;
		pthread_cond_init(&s->cv, NULL);
		if (pthread_create(&s->th, NULL, gb_mpi_slot_main, s) != 0) {
			pthread_cond_destroy(&s->cv);
			break;
		}
		l->k++;
	}
	pthread_sigmask(SIG_SETMASK, &old, NULL);
	if (l->k < k)
		fprintf(stderr, "gimbal run --mpi: %d of %d compute threads started\n", l->k, k);
	if (l->k == 0) {
		gb_mpi_pool_stop(l);
		return -1;
	}
	return 0;
}

/* Slots idle. */
static int gb_mpi_pool_idle(gb_mpi_pool *l)
{
	int i, n = 0;

	pthread_mutex_lock(&l->mu);
	for (i = 0; i < l->k; i++)
		n += l->slot[i].state == GB_SLOT_IDLE;
	pthread_mutex_unlock(&l->mu);
	return n;
}

/* Unit u to an idle thread (there is one: gb_mpi_pool_idle). */
static void gb_mpi_pool_give(gb_mpi_pool *l, size_t u)
{
	int i;

	pthread_mutex_lock(&l->mu);
	for (i = 0; i < l->k; i++) {
		gb_mpi_slot *s = &l->slot[i];

		if (s->state == GB_SLOT_IDLE) {
			s->unit = u;
			s->state = GB_SLOT_BUSY;
			pthread_cond_signal(&s->cv);
			break;
		}
	}
	pthread_mutex_unlock(&l->mu);
}

/* A ready slot's output into *o (the slot goes idle): 1, or 0 when none is ready. */
static int gb_mpi_pool_take(gb_mpi_pool *l, gb_mpi_out *o)
{
	int i, got = 0;

	pthread_mutex_lock(&l->mu);
	for (i = 0; i < l->k && l->nready > 0; i++) {
		gb_mpi_slot *s = &l->slot[i];

		if (s->state != GB_SLOT_READY)
			continue;
		o->unit = s->unit;
		o->thread = i;
		o->bytes = s->bytes;
		o->len = s->len;
		o->rc = s->rc;
		o->prob = s->prob;
		s->bytes = NULL;
		s->state = GB_SLOT_IDLE;
		l->nready--;
		got = 1;
		break;
	}
	pthread_mutex_unlock(&l->mu);
	return got;
}

/* Sleep until a slot is ready, or us microseconds (us < 0: no limit) have passed. */
static void gb_mpi_pool_wait(gb_mpi_pool *l, long us)
{
	struct timespec ts;

	clock_gettime(CLOCK_REALTIME, &ts);
	ts.tv_nsec += (us > 0 ? us : 0) * 1000L;
	ts.tv_sec += ts.tv_nsec / 1000000000L;
	ts.tv_nsec %= 1000000000L;
	pthread_mutex_lock(&l->mu);
	while (l->nready == 0)
		if ((us < 0 ? pthread_cond_wait(&l->ready, &l->mu)
			    : pthread_cond_timedwait(&l->ready, &l->mu, &ts)) == ETIMEDOUT)
			break;
	pthread_mutex_unlock(&l->mu);
}

/* The units settle tasks of the round (stage 1) or the job's units (0); the threads idle. */
static void gb_mpi_pool_stage(gb_mpi_pool *l, int stage)
{
	pthread_mutex_lock(&l->mu);
	l->stage = stage;
	pthread_mutex_unlock(&l->mu);
}

/* ---- messages ------------------------------------------------------------------------- */

/* Send unit u (or STOP when u is SIZE_MAX) to rank. */
static void gb_mpi_send_task(int rank, size_t u)
{
	uint64_t v = (uint64_t)u;

	if (u == SIZE_MAX)
		MPI_Send(NULL, 0, MPI_BYTE, rank, GB_TAG_STOP, MPI_COMM_WORLD);
	else
		MPI_Send(&v, 1, MPI_UINT64_T, rank, GB_TAG_TASK, MPI_COMM_WORLD);
}

/* A worker's answer [u64 unit][u64 thread][payload] (status st) into *o (o->bytes the
 * payload, malloc'd; o->rc GB_OK for a result). 0, or -1 out of memory. */
static int gb_mpi_recv_msg(const MPI_Status *st, gb_mpi_out *o)
{
	int count = 0;
	unsigned char *buf;
	uint64_t v[2] = { 0, 0 };

	MPI_Get_count(st, MPI_BYTE, &count);
	buf = malloc(count > 0 ? (size_t)count : 1);
	if (buf == NULL)
		return -1;
	MPI_Recv(buf, count, MPI_BYTE, st->MPI_SOURCE, st->MPI_TAG, MPI_COMM_WORLD,
		 MPI_STATUS_IGNORE);
	memset(o, 0, sizeof *o);
	o->unit = SIZE_MAX;
	o->rc = st->MPI_TAG == GB_TAG_RESULT ? GB_OK : GB_EINVAL;
	if (count >= (int)sizeof v) {
		memcpy(v, buf, sizeof v);
		o->unit = (size_t)v[0];
		o->thread = v[1] < GB_MPI_MAX_THREADS ? (int)v[1] : 0;
		o->len = (size_t)count - sizeof v;
		memmove(buf, buf + sizeof v, o->len);
		o->bytes = buf;
	} else {
		free(buf);
	}
	if (o->rc != GB_OK) {   /* the problem's struct, or one saying where */
		if (o->bytes != NULL && o->len == sizeof o->prob)
			memcpy(&o->prob, o->bytes, sizeof o->prob);
		else
			gb_problem_set(&o->prob, 500, "job-failed", NULL, "", "unit %zu failed on "
				       "rank %d", o->unit, st->MPI_SOURCE);
	}
	return 0;
}

/* Output o of thread o->thread of rank: recorded and kept, or its unit failed. */
static void gb_mpi_got(gb_mpi_run *r, gb_mpi_out *o, int rank, int *store_failed)
{
	if (rank < r->ranks && o->thread < r->first[rank + 1] - r->first[rank])
		r->ran[r->first[rank] + o->thread]++;
	if (o->rc == GB_OK) {
		if (gb_mpi_accept(r, o->unit, o->bytes, o->len) != 0)
			*store_failed = r->failed = 1;
	} else {
		free(o->bytes);
		gb_mpi_fail(r, o->unit, &o->prob);
	}
	o->bytes = NULL;
}

/* The master loop: every unit done (or failed, or the store failing), every request of
 * the other ranks' threads answered with STOP. Returns 0, -1 when the store failed, -2
 * on a signal (gb_mpi_stop_sig). */
static int gb_mpi_master(gb_mpi_run *r, gb_mpi_pool *l)
{
	int stopped = 0, store_failed = 0, local_done = 0;
	long backoff = 20;   /* us */
	gb_mpi_out o;

	for (;;) {
		int flag = 0, progressed = 0;
		MPI_Status st;

		if (gb_mpi_stop_sig)
			return -2;
		/* the local threads */
		while (gb_mpi_pool_take(l, &o)) {
			gb_mpi_got(r, &o, 0, &store_failed);
			progressed = 1;
		}
		while (!local_done && gb_mpi_pool_idle(l) > 0) {
			size_t u = gb_mpi_take(r);

			if (u == SIZE_MAX)
				local_done = 1;
			else
				gb_mpi_pool_give(l, u);
			progressed = 1;
		}
		/* the other ranks' threads: a request (ready, or an answer) each */
		MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
		if (flag) {
			size_t next;

			if (gb_mpi_recv_msg(&st, &o) != 0) {
				fprintf(stderr, "gimbal run --mpi: out of memory\n");
				MPI_Abort(MPI_COMM_WORLD, 1);
			}
			if (st.MPI_TAG != GB_TAG_READY)
				gb_mpi_got(r, &o, st.MPI_SOURCE, &store_failed);
			free(o.bytes);
			next = gb_mpi_take(r);
			gb_mpi_send_task(st.MPI_SOURCE, next);
			stopped += next == SIZE_MAX;
			progressed = 1;
		}
		if (local_done && gb_mpi_pool_idle(l) == l->k && stopped == r->slots)
			break;
		if (progressed) {
			backoff = 20;
		} else {
			gb_mpi_pool_wait(l, backoff);
			if (backoff < 1000)
				backoff *= 2;
		}
	}
	return store_failed ? -1 : 0;
}

/* A worker rank's answer for thread o->thread: the output of o->unit, or its problem
 * (a request for the next unit too). */
static void gb_mpi_answer(const gb_mpi_out *o)
{
	uint64_t v[2] = { (uint64_t)o->unit, (uint64_t)o->thread };
	size_t len = o->rc == GB_OK ? o->len : sizeof o->prob;
	unsigned char *msg = malloc(sizeof v + len);

	if (msg == NULL || len > (size_t)INT32_MAX - sizeof v) {
		fprintf(stderr, "gimbal run --mpi: rank: unit %zu: output too large or out of "
			"memory\n", o->unit);
		MPI_Abort(MPI_COMM_WORLD, 1);
		return;
	}
	memcpy(msg, v, sizeof v);
	if (o->rc == GB_OK && len > 0)
		memcpy(msg + sizeof v, o->bytes, len);
	else if (o->rc != GB_OK)
		memcpy(msg + sizeof v, &o->prob, sizeof o->prob);
	MPI_Send(msg, (int)(sizeof v + len), MPI_BYTE, 0,
		 o->rc == GB_OK ? GB_TAG_RESULT : GB_TAG_FAIL, MPI_COMM_WORLD);
	free(msg);
}

/*
 * A worker rank: one request to the master for each of its threads, then each thread
 * runs the unit the answer names (with stage a settle task of the round) and its output
 * is the next request, until every thread's request is answered with STOP. The main
 * thread sleeps between messages as the master's does (MPI_Iprobe, then a wait for a
 * thread's output of 20 us doubling to 1 ms while a request is out; no limit while every
 * thread runs a unit).
 */
static void gb_mpi_worker(gb_mpi_pool *l, int stage)
{
	int pending = l->k, stops = 0, i;
	long backoff = 20;   /* us */
	gb_mpi_out o;

	gb_mpi_pool_stage(l, stage);
	for (i = 0; i < l->k; i++)
		MPI_Send(NULL, 0, MPI_BYTE, 0, GB_TAG_READY, MPI_COMM_WORLD);
	while (stops < l->k) {
		int flag = 0, progressed = 0;
		MPI_Status st;

		while (gb_mpi_pool_take(l, &o)) {
			gb_mpi_answer(&o);
			free(o.bytes);
			pending++;
			progressed = 1;
		}
		if (pending > 0)
			MPI_Iprobe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
		if (flag) {
			uint64_t v = 0;

			MPI_Recv(&v, 1, MPI_UINT64_T, 0, st.MPI_TAG, MPI_COMM_WORLD,
				 MPI_STATUS_IGNORE);
			pending--;
			if (st.MPI_TAG == GB_TAG_TASK)
				gb_mpi_pool_give(l, (size_t)v);
			else
				stops++;
			progressed = 1;
		}
		if (progressed) {
			backoff = 20;
		} else {
			gb_mpi_pool_wait(l, pending > 0 ? backoff : -1);
			if (backoff < 1000)
				backoff *= 2;
		}
	}
}

/* ---- the command -------------------------------------------------------------------- */

static int gb_mpi_read(const char *path, gb_buf *b)
{
	FILE *f = strcmp(path, "-") == 0 ? stdin : fopen(path, "rb");
	char chunk[65536];
	size_t n;
	int rc = 0;

	if (f == NULL) {
		fprintf(stderr, "gimbal run --mpi: cannot open %s\n", path);
		return -1;
	}
	while (rc == 0 && (n = fread(chunk, 1, sizeof chunk, f)) > 0)
		rc = gb_buf_add(b, chunk, n);
	if (rc != 0 || ferror(f)) {
		fprintf(stderr, "gimbal run --mpi: cannot read %s\n", path);
		rc = -1;
	}
	if (f != stdin)
		fclose(f);
	return rc;
}

static void gb_mpi_problem(const gb_problem *p)
{
	char *text = gb_problem_json(p, NULL);

	fprintf(stderr, "%s\n", text ? text : p->detail);
	free(text);
}

/* Rank 0 before the units: the job's canonical text to broadcast (*canon malloc'd;
 * *canon NULL: nothing to run, *rc the exit status, already printed). */
static void gb_mpi_prepare(const char *spec, const char *db, int no_cache, gb_job **job,
			   gb_store **store, char id[GB_ID_LEN + 1], const char *started,
			   int *rc)
{
	char err[512], *result = NULL;
	gb_problem p;
	gb_state st;
	size_t len;
	gb_buf text;

	*rc = 1;
	gb_buf_init(&text, GB_MPI_MAX_SPEC);
	if (gb_mpi_read(spec, &text) != 0)
		goto out;
	*job = gb_job_parse_ex(text.data ? text.data : "", text.len,
			       no_cache ? NULL : gb_store_lookup_done, (void *)db, &p);
	if (*job == NULL) {
		gb_mpi_problem(&p);
		*rc = 2;
		goto out;
	}
	if (gb_job_id_get(*job, id) != 0) {
		fprintf(stderr, "gimbal run --mpi: cannot compute the job id\n");
		goto fail;
	}
	if (!no_cache) {
		*store = gb_store_new(db, err, sizeof err);
		if (*store == NULL) {
			fprintf(stderr, "gimbal run --mpi: %s (--no-cache runs without a store)\n",
				err);
			goto fail;
		}
		if (gb_store_result(*store, id, &st, &result, &len) == GB_STORE_OK &&
		    st == GB_STATE_DONE) {
			*rc = fwrite(result, 1, len, stdout) != len || fflush(stdout) != 0;
			free(result);
			goto fail;   /* done: nothing to run */
		}
		free(result);
		if (gb_mpi_store_own(*store, db, *job, id, started, rc) != 0)
			goto fail;
	}
	*rc = 0;
	goto out;
fail:
	gb_job_free(*job);
	*job = NULL;
	gb_store_free(*store);
	*store = NULL;
out:
	gb_buf_clear(&text);
}

/* The job's row as failed with problem p, as the daemon writes a failed job (instance
 * /v1/jobs/<id>, the progress reached); a row a daemon owns (queued, running) or a done
 * one is left alone. */
static void gb_mpi_store_failed(gb_mpi_run *r, const char *started, const gb_problem *p)
{
	char instance[16 + GB_ID_LEN], *error;
	int rc;

	if (r->store == NULL || r->empty)
		return;
	snprintf(instance, sizeof instance, "/v1/jobs/%s", r->id);
	error = gb_problem_json(p, instance);
	if (error == NULL) {
		fprintf(stderr, "gimbal run --mpi: out of memory: the job's row was not "
			"written\n");
		return;
	}
	rc = gb_store_put_failed(r->store, r->id, gb_job_kind(r->job),
				 gb_job_canonical(r->job), gb_job_canonical_len(r->job), started,
				 error, r->n ? (double)r->done / (double)r->n : 0,
				 gb_mpi_owned ? &gb_mpi_owner : NULL);
	if (rc == GB_STORE_ERROR)
		fprintf(stderr, "gimbal run --mpi: the failed job's row was not written: %s\n",
			gb_store_errmsg(r->store));
	free(error);
}

/* Stopped by a signal in the master's loop: the failed row, the restart hint, exit. */
static void gb_mpi_stopped(gb_mpi_run *r, const char *started)
{
	int sig = (int)gb_mpi_stop_sig;
	gb_problem p;

	if (r->stage) {
		gb_problem_set(&p, 500, "job-failed", NULL, "", "the MPI run stopped on signal "
			       "%d (mpirun ends every rank when one is lost, or the run was "
			       "cancelled) in settling round %zu with %zu of its %zu tasks "
			       "recorded in the store; the same command runs the rest", sig,
			       r->round + 1, r->done, r->n);
		gb_mpi_store_failed(r, started, &p);
		fprintf(stderr, "gimbal run --mpi: stopped by signal %d (mpirun ends every rank "
			"when one is lost, or the run was cancelled): %zu of %zu tasks of settling "
			"round %zu recorded in the store; the same command runs the rest\n", sig,
			r->done, r->n, r->round + 1);
		fflush(stderr);
		_exit(128 + sig);
	}
	gb_problem_set(&p, 500, "job-failed", NULL, "", "the MPI run stopped on signal %d "
		       "(mpirun ends every rank when one is lost, or the run was cancelled) "
		       "with %zu of %zu units recorded in the store; the same command runs "
		       "the rest", sig, r->done, r->n);
	gb_mpi_store_failed(r, started, &p);
	fprintf(stderr, "gimbal run --mpi: stopped by signal %d (mpirun ends every rank when "
		"one is lost, or the run was cancelled): %zu of %zu units recorded in the store; "
		"the same command runs the rest\n", sig, r->done, r->n);
	fflush(stderr);
	_exit(128 + sig);
}

/* The result text of rank 0: stored (a result a daemon stored first stands), printed.
 * Takes result. The exit status. */
static int gb_mpi_deliver(gb_mpi_run *r, const char *started, char *result, size_t len)
{
	char *stored = NULL;
	size_t stored_len = 0;
	gb_state st;
	int rc = 1;

	if (r->store != NULL) {
		if (gb_store_put_done(r->store, r->id, gb_job_kind(r->job),
				      gb_job_canonical(r->job), gb_job_canonical_len(r->job),
				      started, result, len) != GB_STORE_OK) {
			fprintf(stderr, "gimbal run --mpi: warning: the result was not stored: %s\n",
				gb_store_errmsg(r->store));
		} else {
			gb_store_task_clear(r->store, r->id);
			/* a daemon on the same store may have finished first: its bytes stand */
			if (gb_store_result(r->store, r->id, &st, &stored, &stored_len) ==
			    GB_STORE_OK && st == GB_STATE_DONE) {
				free(result);
				result = stored;
				len = stored_len;
			} else {
				free(stored);
			}
		}
	}
	if (fwrite(result, 1, len, stdout) == len && fflush(stdout) == 0)
		rc = 0;
	else
		fprintf(stderr, "gimbal run --mpi: cannot write the result\n");
	free(result);
	return rc;
}

/* Rank 0 after the units: reduce, store, print. The exit status. */
static int gb_mpi_finish(gb_mpi_run *r, const char *started)
{
	char *result = NULL;
	size_t len = 0;
	gb_problem p;

	if (r->empty) {
		double t = gb_mpi_now() - r->t0;

		printf("{\"ranks\":%d,\"units\":%zu,\"seconds\":%.6f,\"units_per_second\":%.1f}\n",
		       r->ranks, r->n, t, t > 0 ? (double)r->n / t : 0.0);
		return 0;
	}
	if (r->n > 1)
		fprintf(stderr, "gimbal run --mpi: reducing the %zu units on rank 0\n", r->n);
	if (gb_job_reduce_units(r->job, (const unsigned char *const *)r->bytes, r->lens,
				&result, &len, &p) != GB_OK) {
		gb_mpi_problem(&p);
		if (r->store != NULL && strstr(p.detail, "another build") != NULL &&
		    gb_store_task_clear(r->store, r->id) == GB_STORE_OK)
			fprintf(stderr, "gimbal run --mpi: the recorded units were removed; run "
				"again to compute them with this build\n");
		gb_mpi_store_failed(r, started, &p);
		return 1;
	}
	return gb_mpi_deliver(r, started, result, len);
}

/* ---- a staged reduce: the settling rounds over the ranks -------------------------------- */

#define GB_MPI_GROUP (16u << 20)   /* bytes of one broadcast of items, about */

/* MPI_Bcast of len bytes from rank 0, in pieces that an int counts. */
static void gb_mpi_bcast_bytes(unsigned char *b, size_t len)
{
	while (len > 0) {
		int n = len > (1u << 30) ? (1 << 30) : (int)len;

		MPI_Bcast(b, n, MPI_BYTE, 0, MPI_COMM_WORLD);
		b += n;
		len -= (size_t)n;
	}
}

/*
 * Rank 0's n items (bytes[i], lens[i]) to every rank: the lengths, then the items in
 * groups of about GB_MPI_GROUP bytes (one broadcast a group, not one an item: a round may
 * have thousands of small tasks), each rank cutting the same groups from the lengths. On
 * the other ranks bytes[i] is malloc'd here. 0, or -1 out of memory (the run must abort).
 */
static int gb_mpi_bcast_items(int rank, size_t n, unsigned char **bytes, size_t *lens)
{
	uint64_t *l = calloc(n ? n : 1, sizeof *l);
	unsigned char *g = NULL;
	size_t i = 0, j, cap = 0;
	int rc = 0;

	if (l == NULL)
		return -1;
	for (j = 0; rank == 0 && j < n; j++)
		l[j] = lens[j];
	MPI_Bcast(l, (int)n, MPI_UINT64_T, 0, MPI_COMM_WORLD);
	while (i < n && rc == 0) {
		size_t tot = (size_t)l[i], e = i + 1, at = 0;

		while (e < n && tot + l[e] <= GB_MPI_GROUP)
			tot += (size_t)l[e++];
		if (tot > cap) {
			free(g);
			cap = tot;
			g = malloc(cap);
			if (g == NULL)
				return -1;
		}
		for (j = i; rank == 0 && j < e; at += lens[j], j++)
			memcpy(g + at, bytes[j], lens[j]);
		gb_mpi_bcast_bytes(g, tot);
		for (j = i, at = 0; rank != 0 && j < e; at += (size_t)l[j], j++) {
			bytes[j] = malloc(l[j] ? (size_t)l[j] : 1);
			if (bytes[j] == NULL) {
				rc = -1;
				break;
			}
			memcpy(bytes[j], g + at, (size_t)l[j]);
			lens[j] = (size_t)l[j];
		}
		i = e;
	}
	free(g);
	free(l);
	return rc;
}

static void gb_mpi_free_items(size_t n, unsigned char **bytes)
{
	size_t i;

	for (i = 0; bytes != NULL && i < n; i++) {
		free(bytes[i]);
		bytes[i] = NULL;
	}
}

/* A rank other than 0 whose copy of the staged reduce failed: the ranks would differ. */
static void gb_mpi_stage_lost(int rank, const char *what, const gb_problem *p)
{
	fprintf(stderr, "gimbal run --mpi: rank %d: %s: %s\n", rank, what, p->detail);
	MPI_Abort(MPI_COMM_WORLD, 1);
}

/*
 * Rank 0's round q of the staged reduce (q->n tasks, q->key0 set): its recorded tasks
 * from the rows of the earlier run, the others handed out as the units were, recorded.
 * Returns gb_mpi_master's status.
 */
static int gb_mpi_round(gb_mpi_run *r, gb_mpi_run *q, gb_mpi_pool *l)
{
	size_t i, k;
	int mrc;

	for (i = 0; i < r->nrows; i++) {
		gb_mpi_row *row = &r->rows[i];

		if (row->bytes == NULL || row->key < q->key0 || row->key >= q->key0 + q->n)
			continue;
		k = row->key - q->key0;
		q->bytes[k] = row->bytes;   /* taken */
		q->lens[k] = row->len;
		row->bytes = NULL;
		q->done++;
		q->from_store++;
	}
	for (k = 0; k < q->n; k++)
		if (q->bytes[k] == NULL)
			q->todo[q->ntodo++] = k;
	q->t0 = gb_mpi_now();
	if (q->from_store > 0)
		fprintf(stderr, "gimbal run --mpi: settling round %zu: %zu of %zu tasks recorded "
			"by an earlier run; running the other %zu\n", q->round + 1, q->from_store,
			q->n, q->ntodo);
	gb_mpi_pool_stage(l, 1);
	gb_mpi_in_loop = 1;
	mrc = gb_mpi_master(q, l);
	gb_mpi_in_loop = 0;
	return mrc;
}

/*
 * For the tests only: GIMBAL_MPI_TEST_PAUSE_MS=N makes rank 0 sleep N ms (at most 10 s)
 * before each settling round, so that a test can see the run under way and kill it
 * there whatever the machine's speed (a small job's settling takes milliseconds).
 */
static void gb_mpi_test_pause(void)
{
	const char *v = getenv("GIMBAL_MPI_TEST_PAUSE_MS");
	long ms = v != NULL ? strtol(v, NULL, 10) : 0;
	struct timespec ts;

	if (ms <= 0)
		return;
	if (ms > 10000)
		ms = 10000;
	ts.tv_sec = ms / 1000;
	ts.tv_nsec = (ms % 1000) * 1000000L;
	while (nanosleep(&ts, &ts) != 0 && errno == EINTR)
		;
}

/*
 * Rank 0 after the units of a job with a staged reduce (api.h gb_job_stage_*: a micm
 * basin job's settling rounds): the units' bytes to every rank, the map on each (every
 * rank holds the same basin), then round by round: the round's tasks handed out as the
 * units were (dynamic, recorded in the store under GB_MPI_ROUND_KEY, so that a restart
 * runs only the unrecorded ones), their bytes to every rank, which loads them all and
 * runs the round's reduce (so every rank holds the same basin again); then the check,
 * the fractal measures and the result on rank 0 alone. Traffic: the units once to each
 * rank (25 bytes a cell), then about 2 bytes a settled cell a round to each rank; the
 * other way (each rank receiving the labels fixed for the round) costs 2 bytes a cell of
 * the grid a round. The exit status.
 */
static int gb_mpi_stage_master(gb_mpi_run *r, gb_mpi_pool *l, const char *started)
{
	gb_mpi_run q;
	gb_problem p;
	int32_t ok;
	size_t round, m, tasks = 0, from_store = 0;
	char *result = NULL;
	size_t len = 0;
	int rc = 1, mrc;

	fprintf(stderr, "gimbal run --mpi: the %zu units to every rank; the map on each, then "
		"the settling rounds over the %d ranks\n", r->n, r->ranks);
	if (gb_mpi_bcast_items(0, r->n, r->bytes, r->lens) != 0) {
		fprintf(stderr, "gimbal run --mpi: out of memory\n");
		MPI_Abort(MPI_COMM_WORLD, 1);
	}
	memset(&p, 0, sizeof p);
	ok = gb_job_stage_begin(r->job, (const unsigned char *const *)r->bytes, r->lens, &p) ==
	     GB_OK;
	MPI_Bcast(&ok, 1, MPI_INT32_T, 0, MPI_COMM_WORLD);
	gb_mpi_free_items(r->n, r->bytes);   /* loaded: the map holds them */
	if (!ok) {
		gb_mpi_problem(&p);
		gb_mpi_store_failed(r, started, &p);
		return 1;
	}
	for (round = 0; (m = gb_job_stage_tasks(r->job)) > 0; round++) {
		gb_mpi_test_pause();
		memset(&q, 0, sizeof q);
		q.job = r->job;
		q.store = r->store;
		memcpy(q.id, r->id, sizeof q.id);
		q.ranks = r->ranks;
		q.slots = r->slots;
		q.first = r->first;
		q.ran = r->ran + r->first[r->ranks];   /* the tasks' counts after the units' */
		q.stage = 1;
		q.round = round;
		q.n = m;
		q.key0 = GB_MPI_ROUND_KEY(r->n, round);
		q.bytes = calloc(m, sizeof *q.bytes);
		q.lens = calloc(m, sizeof *q.lens);
		q.todo = calloc(m, sizeof *q.todo);
		if (q.bytes == NULL || q.lens == NULL || q.todo == NULL) {
			fprintf(stderr, "gimbal run --mpi: out of memory\n");
			MPI_Abort(MPI_COMM_WORLD, 1);
		}
		mrc = gb_mpi_round(r, &q, l);
		if (mrc == -2 || gb_mpi_stop_sig)
			gb_mpi_stopped(&q, started);
		ok = mrc == 0 && !q.failed;
		MPI_Bcast(&ok, 1, MPI_INT32_T, 0, MPI_COMM_WORLD);
		if (!ok) {
			if (q.failed && mrc == 0) {
				fprintf(stderr, "gimbal run --mpi: settle task %zu of round %zu failed "
					"(%zu of %zu done%s):\n", q.failed_unit, round + 1, q.done,
					q.n, r->store ? ", recorded" : "");
				gb_mpi_problem(&q.prob);
				gb_mpi_store_failed(r, started, &q.prob);
			}
			gb_mpi_free_items(m, q.bytes);
			free(q.bytes);
			free(q.lens);
			free(q.todo);
			gb_job_stage_abort(r->job);
			return 1;
		}
		if (gb_mpi_bcast_items(0, m, q.bytes, q.lens) != 0) {
			fprintf(stderr, "gimbal run --mpi: out of memory\n");
			MPI_Abort(MPI_COMM_WORLD, 1);
		}
		for (m = 0; m < q.n && ok; m++)
			ok = gb_job_stage_load(r->job, m, q.bytes[m], q.lens[m], &p) == GB_OK;
		if (ok)
			ok = gb_job_stage_reduce(r->job, &p) == GB_OK;
		tasks += q.n;
		from_store += q.from_store;
		gb_mpi_free_items(q.n, q.bytes);
		free(q.bytes);
		free(q.lens);
		free(q.todo);
		if (!ok) {   /* the same on every rank, which may abort first */
			gb_mpi_problem(&p);
			gb_mpi_store_failed(r, started, &p);
			MPI_Abort(MPI_COMM_WORLD, 1);
		}
	}
	fprintf(stderr, "gimbal run --mpi: settled in %zu rounds of %zu tasks (%zu from the "
		"store); the check and the result on rank 0\n", round, tasks, from_store);
	gb_mpi_spread(r, r->ran + r->first[r->ranks], "settle tasks");
	if (gb_job_stage_finish(r->job, &result, &len, &p) != GB_OK) {
		gb_mpi_problem(&p);
		gb_mpi_store_failed(r, started, &p);
		return 1;
	}
	rc = gb_mpi_deliver(r, started, result, len);
	return rc;
}

/* A rank other than 0 in a staged reduce: as rank 0 but the handing out and the end. */
static void gb_mpi_stage_worker(const gb_job *job, gb_mpi_pool *pool, int rank)
{
	size_t n = gb_job_nunits(job), m;
	unsigned char **b = calloc(n, sizeof *b);
	size_t *l = calloc(n, sizeof *l);
	gb_problem p;
	gb_status rc;
	int32_t ok = 0;

	if (b == NULL || l == NULL || gb_mpi_bcast_items(rank, n, b, l) != 0) {
		fprintf(stderr, "gimbal run --mpi: rank %d: out of memory\n", rank);
		MPI_Abort(MPI_COMM_WORLD, 1);
		return;
	}
	memset(&p, 0, sizeof p);
	rc = gb_job_stage_begin(job, (const unsigned char *const *)b, l, &p);
	gb_mpi_free_items(n, b);
	free(b);
	free(l);
	MPI_Bcast(&ok, 1, MPI_INT32_T, 0, MPI_COMM_WORLD);
	if (ok && rc != GB_OK)
		gb_mpi_stage_lost(rank, "the map", &p);
	while (ok && (m = gb_job_stage_tasks(job)) > 0) {
		size_t k;

		gb_mpi_worker(pool, 1);
		MPI_Bcast(&ok, 1, MPI_INT32_T, 0, MPI_COMM_WORLD);
		if (!ok)
			break;
		b = calloc(m, sizeof *b);
		l = calloc(m, sizeof *l);
		if (b == NULL || l == NULL || gb_mpi_bcast_items(rank, m, b, l) != 0) {
			fprintf(stderr, "gimbal run --mpi: rank %d: out of memory\n", rank);
			MPI_Abort(MPI_COMM_WORLD, 1);
			return;
		}
		for (k = 0; k < m; k++)
			if (gb_job_stage_load(job, k, b[k], l[k], &p) != GB_OK)
				gb_mpi_stage_lost(rank, "a settle task's bytes", &p);
		gb_mpi_free_items(m, b);
		free(b);
		free(l);
		if (gb_job_stage_reduce(job, &p) != GB_OK)
			gb_mpi_stage_lost(rank, "a round's reduce", &p);
	}
	gb_job_stage_abort(job);
}

/* ---- compute threads per rank --------------------------------------------------------- */

/*
 * The compute threads of this rank: want (--threads; 0: the default), by default the
 * cores this process may use (sched_getaffinity) divided among the ranks of its node
 * (MPI_COMM_TYPE_SHARED) whose cores overlap its own: all of them when mpirun did not
 * bind the ranks, only itself when each rank has cores of its own (Slurm's
 * --cpus-per-task, mpirun --map-by slot:PE=K), at least 1. Collective on MPI_COMM_WORLD
 * (every rank has the same want). Rank 0 gets every rank's count as *first (malloc'd,
 * [size + 1], rank i's threads are first[i] .. first[i + 1] - 1). The count, or -1 out
 * of memory. Says on stderr when the threads of a node's ranks have fewer cores than
 * the node has online (mpirun binds each rank to one core at -np 1 and 2).
 */
static int gb_mpi_threads(int want, int rank, int size, int **first)
{
	long online = sysconf(_SC_NPROCESSORS_ONLN);
	int cores = online > 0 ? (int)online : 1, k = want, i, rc = 0;
	int32_t k32, *all = NULL;
#ifdef __linux__
	cpu_set_t mine;

	CPU_ZERO(&mine);
	if (sched_getaffinity(0, sizeof mine, &mine) == 0 && CPU_COUNT(&mine) > 0)
		cores = CPU_COUNT(&mine);
	if (want == 0) {
		cpu_set_t *node = NULL, any, x;
		MPI_Comm local;
		int nlocal = 1, me = 0, share = 0;

		MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL,
				    &local);
		MPI_Comm_size(local, &nlocal);
		MPI_Comm_rank(local, &me);
		node = malloc((size_t)nlocal * sizeof *node);
		if (node == NULL)
			MPI_Abort(MPI_COMM_WORLD, 1);
		MPI_Allgather(&mine, (int)sizeof mine, MPI_BYTE, node, (int)sizeof mine, MPI_BYTE,
			      local);
		MPI_Comm_free(&local);
		CPU_ZERO(&any);
		for (i = 0; i < nlocal; i++) {
			CPU_AND(&x, &mine, &node[i]);
			share += CPU_COUNT(&x) > 0;
			CPU_OR(&any, &any, &node[i]);
		}
		k = cores / (share > 0 ? share : 1);
		if (me == 0 && CPU_COUNT(&any) < online)
			fprintf(stderr, "gimbal run --mpi: the %d ranks on this node may use %d of "
				"its %ld cores (mpirun binds each rank to one core at -np 1 and 2: "
				"--bind-to none, or --map-by slot:PE=K, gives a rank more; "
				"--threads K sets the threads of a rank)\n", nlocal,
				CPU_COUNT(&any), online);
		free(node);
	}
#else
	if (want == 0) {
		MPI_Comm local;
		int nlocal = 1;

		MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL,
				    &local);
		MPI_Comm_size(local, &nlocal);
		MPI_Comm_free(&local);
		k = cores / nlocal;
	}
#endif
	if (k < 1)
		k = 1;
	if (want > cores)
		fprintf(stderr, "gimbal run --mpi: rank %d: %d compute threads on the %d cores "
			"it may use\n", rank, want, cores);
	k32 = k;
	if (rank == 0 && (all = malloc((size_t)size * sizeof *all)) == NULL)
		rc = -1;
	MPI_Gather(&k32, 1, MPI_INT32_T, all, 1, MPI_INT32_T, 0, MPI_COMM_WORLD);
	if (rank == 0 && rc == 0) {
		*first = malloc((size_t)(size + 1) * sizeof **first);
		if (*first == NULL) {
			rc = -1;
		} else {
			(*first)[0] = 0;
			for (i = 0; i < size; i++)
				(*first)[i + 1] = (*first)[i] + all[i];
		}
	}
	free(all);
	return rc == 0 ? k : -1;
}

/* The value of option opt (--empty-units, --threads), in [1, max]; 0, or -1. */
static int gb_mpi_count(const char *opt, const char *s, long long max, size_t *k)
{
	char *end;
	long long v = strtoll(s, &end, 10);

	if (s[0] < '0' || s[0] > '9' || *end != '\0' || v < 1 || v > max) {
		fprintf(stderr, "gimbal run --mpi: %s must be an integer in [1, %lld], not "
			"'%s'\n", opt, max, s);
		return -1;
	}
	*k = (size_t)v;
	return 0;
}

int gb_mpi_main(int argc, char **argv)
{
	const char *spec = NULL, *db = gb_config_db_default();
	char started[GB_TIME_LEN] = "";
	int rank = 0, size = 1, provided = 0, no_cache = 0, a, rc = 0;
	size_t empty = 0, threads = 0, i;
	gb_mpi_run r;
	gb_mpi_pool l;
	int *first = NULL, k;
	gb_job *job = NULL;
	gb_store *store = NULL;
	char *canon = NULL;
	uint64_t clen = 0;
	int32_t go = 1;
	gb_problem p;
	int mrc, staged = 0;

	for (a = 0; a < argc; a++) {
		if (strcmp(argv[a], "--mpi") == 0) {
			continue;
		} else if (strcmp(argv[a], "--help") == 0 || strcmp(argv[a], "-h") == 0) {
			fputs(gb_mpi_usage, stdout);
			return 0;
		} else if (strcmp(argv[a], "--no-cache") == 0) {
			no_cache = 1;
		} else if (strcmp(argv[a], "--db") == 0 && a + 1 < argc) {
			db = argv[++a];
		} else if (strncmp(argv[a], "--db=", 5) == 0) {
			db = argv[a] + 5;
		} else if (strcmp(argv[a], "--empty-units") == 0 && a + 1 < argc) {
			if (gb_mpi_count("--empty-units", argv[++a], 100000000LL, &empty) != 0)
				return 2;
		} else if (strcmp(argv[a], "--threads") == 0 && a + 1 < argc) {
			if (gb_mpi_count("--threads", argv[++a], GB_MPI_MAX_THREADS, &threads) != 0)
				return 2;
		} else if (spec == NULL && (argv[a][0] != '-' || strcmp(argv[a], "-") == 0)) {
			spec = argv[a];
		} else {
			fprintf(stderr, "gimbal run --mpi: unexpected argument '%s'\n%s", argv[a],
				gb_mpi_usage);
			return 2;
		}
	}
	if ((spec == NULL && empty == 0) || db[0] == '\0') {
		fputs(gb_mpi_usage, stderr);
		return 2;
	}
	if (MPI_Init_thread(NULL, NULL, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) {
		fprintf(stderr, "gimbal run --mpi: MPI_Init_thread failed\n");
		return 1;
	}
	MPI_Comm_rank(MPI_COMM_WORLD, &rank);
	MPI_Comm_size(MPI_COMM_WORLD, &size);
	gb_mpi_is_master = rank == 0;
	signal(SIGTERM, gb_mpi_on_signal);
	signal(SIGINT, gb_mpi_on_signal);
	if (provided < MPI_THREAD_FUNNELED) {   /* the same on every rank */
		if (rank == 0)
			fprintf(stderr, "gimbal run --mpi: this MPI gives thread level %d, below "
				"MPI_THREAD_FUNNELED, which the compute threads need\n", provided);
		rc = 1;
		goto finalize;
	}
	k = gb_mpi_threads((int)threads, rank, size, &first);
	if (k < 0) {
		fprintf(stderr, "gimbal run --mpi: out of memory\n");
		MPI_Abort(MPI_COMM_WORLD, 1);
	}

	/* rank 0 parses and checks the store; everyone gets the canonical text */
	memset(&r, 0, sizeof r);
	if (rank == 0 && empty == 0) {
		gb_clock_rfc3339(started);
		gb_mpi_prepare(spec, db, no_cache, &job, &store, r.id, started, &rc);
		go = job != NULL;
		if (go) {
			clen = gb_job_canonical_len(job);
			canon = malloc(clen + 1);
			if (canon == NULL) {
				fprintf(stderr, "gimbal run --mpi: out of memory\n");
				MPI_Abort(MPI_COMM_WORLD, 1);
			}
			memcpy(canon, gb_job_canonical(job), clen + 1);
		}
	}
	MPI_Bcast(&go, 1, MPI_INT32_T, 0, MPI_COMM_WORLD);
	if (!go)
		goto finalize;
	if (empty == 0) {
		MPI_Bcast(&clen, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD);
		if (rank != 0 && (canon = malloc(clen + 1)) == NULL)
			MPI_Abort(MPI_COMM_WORLD, 1);
		MPI_Bcast(canon, (int)clen, MPI_BYTE, 0, MPI_COMM_WORLD);
		canon[clen] = '\0';
		if (rank != 0) {
			job = gb_job_parse(canon, clen, &p);
			if (job == NULL) {
				fprintf(stderr, "gimbal run --mpi: rank %d cannot parse the job: %s\n",
					rank, p.detail);
				MPI_Abort(MPI_COMM_WORLD, 1);
			}
		}
	}
	if (gb_mpi_pool_start(&l, job, empty > 0, k) != 0)
		MPI_Abort(MPI_COMM_WORLD, 1);
	if (rank != 0) {
		gb_mpi_worker(&l, 0);
		if (empty == 0 && gb_job_staged(job)) {
			int32_t next = 0;

			MPI_Bcast(&next, 1, MPI_INT32_T, 0, MPI_COMM_WORLD);
			if (next)
				gb_mpi_stage_worker(job, &l, rank);
		}
		gb_mpi_pool_stop(&l);
		goto finalize;
	}

	/* the master */
	r.job = job;
	r.empty = empty > 0;
	r.n = r.empty ? empty : gb_job_nunits(job);
	r.store = store;
	r.ranks = size;
	r.first = first;
	r.slots = first[size] - first[1];
	r.ran = calloc(2 * (size_t)first[size], sizeof *r.ran);
	r.bytes = calloc(r.n, sizeof *r.bytes);
	r.lens = calloc(r.n, sizeof *r.lens);
	r.todo = calloc(r.n, sizeof *r.todo);
	if (r.bytes == NULL || r.lens == NULL || r.todo == NULL || r.ran == NULL) {
		fprintf(stderr, "gimbal run --mpi: out of memory\n");
		MPI_Abort(MPI_COMM_WORLD, 1);
	}
	gb_mpi_total = (sig_atomic_t)r.n;
	gb_mpi_has_store = store != NULL;
	if (store != NULL && gb_store_task_each(store, r.id, gb_mpi_load_one, &r) !=
	    GB_STORE_OK)
		fprintf(stderr, "gimbal run --mpi: cannot read the recorded units (%s); running "
			"all of them\n", gb_store_errmsg(store));
	gb_mpi_recorded = (sig_atomic_t)r.done;
	gb_mpi_hb_note(r.n ? (double)r.done / (double)r.n : 0);
	for (i = 0; i < r.n; i++)
		if (r.bytes[i] == NULL)
			r.todo[r.ntodo++] = i;
	r.t0 = gb_mpi_now();
	if (r.from_store > 0)
		fprintf(stderr, "gimbal run --mpi: %zu of %zu units recorded by an earlier run; "
			"running the other %zu\n", r.from_store, r.n, r.ntodo);
	if (r.empty)
		gb_clock_rfc3339(started);

	gb_mpi_in_loop = 1;
	mrc = gb_mpi_master(&r, &l);
	gb_mpi_in_loop = 0;
	if (mrc == -2 || gb_mpi_stop_sig)
		gb_mpi_stopped(&r, started);
	gb_mpi_spread(&r, r.ran, "units");
	rc = mrc != 0 ? 1 : 0;
	staged = !r.empty && gb_job_staged(job);
	if (staged) {   /* the other ranks: on to the settling rounds, or the end */
		int32_t next = rc == 0 && !r.failed;

		MPI_Bcast(&next, 1, MPI_INT32_T, 0, MPI_COMM_WORLD);
		if (next)
			rc = gb_mpi_stage_master(&r, &l, started);
	}
	gb_mpi_pool_stop(&l);
	if (rc == 0 && r.failed) {
		fprintf(stderr, "gimbal run --mpi: unit %zu failed (%zu of %zu done%s):\n",
			r.failed_unit, r.done, r.n, store ? ", recorded" : "");
		gb_mpi_problem(&r.prob);
		gb_mpi_store_failed(&r, started, &r.prob);
		rc = 1;
	} else if (rc == 0 && !staged) {
		rc = gb_mpi_finish(&r, started);
	}
	for (i = 0; i < r.n; i++)
		free(r.bytes[i]);
	for (i = 0; i < r.nrows; i++)
		free(r.rows[i].bytes);
	free(r.rows);
	free(r.bytes);
	free(r.lens);
	free(r.todo);
	free(r.ran);
finalize:
	if (rank == 0)
		gb_mpi_store_release(store, job, r.id, started, rc);
	free(first);
	free(canon);
	gb_job_free(job);
	gb_store_free(store);
	MPI_Finalize();
	return rc;
}

#endif
