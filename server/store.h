/*
 * store.h: the SQLite store of jobs, the server's memory across restarts and its cache.
 *
 * One table, one row per job id. A row is born `queued` (durable before the 202 goes
 * out), a worker claims it (`running`, attempts + 1), and it ends `done` (with the exact
 * result bytes), `failed` or `cancelled` (with a problem as JSON text). Every transition
 * is a conditional UPDATE on the expected current status inside BEGIN IMMEDIATE, so two
 * parties racing for one row (a worker claiming, the HTTP side cancelling, `gimbal run`
 * in another process storing a result) cannot both win, and the row is the truth that
 * the in-memory queue and registry are checked against.
 *
 * Threading: a gb_store is one SQLite connection and belongs to one thread at a time.
 * The daemon opens one for the HTTP thread and one per worker (WAL lets the readers run
 * beside the single writer; busy_timeout plus BEGIN IMMEDIATE serialise the writers
 * without the read-to-write upgrade deadlock). Returns: GB_STORE_OK, GB_STORE_NONE (no
 * such row, or the row was not in the state the call expected), GB_STORE_ERROR (the
 * message is in gb_store_errmsg).
 *
 * Owned rows. A process outside the daemon that runs a job (`gimbal run --mpi`'s rank 0)
 * owns its row while it runs: `running`, with the owner's name ("mpi pid P on HOST"), its
 * host, pid and process start time, and a heartbeat time it refreshes (gb_store_own,
 * gb_store_heartbeat); its result (gb_store_put_done) or its failure (gb_store_put_failed
 * with the owner) ends the row and clears the owner. A daemon never claims, requeues,
 * finishes or cancels an owned row (gb_store_recover, gb_store_submit, gb_store_finish,
 * gb_store_cancel leave it). Every reader (gb_store_get, gb_store_list, gb_store_count,
 * gb_store_result, gb_store_submit, gb_store_recover, gb_store_own) first turns the owned
 * rows whose owner is lost into `failed`, once, with a problem saying so: an owner on
 * this host whose pid is gone, a zombie, or another process's (its start time in
 * /proc/PID/stat differs); an owner on another host (or one whose /proc entry this
 * process cannot read) whose heartbeat is older than GB_STORE_STALE_MS by this host's
 * clock. The readers rather than a periodic sweep: every answer is the truth at the time
 * of the read, with no thread and no window; the cost is one indexed look at the
 * running rows (a few, the daemon's own among them) per read.
 */
#ifndef GB_STORE_H
#define GB_STORE_H

#include <stddef.h>

#include "server/clock.h"
#include "server/hash.h"

enum { GB_STORE_ERROR = -1, GB_STORE_OK = 0, GB_STORE_NONE = 1 };

typedef enum gb_state {
	GB_STATE_QUEUED = 0,
	GB_STATE_RUNNING,
	GB_STATE_DONE,
	GB_STATE_FAILED,
	GB_STATE_CANCELLED,
	GB_STATE_COUNT
} gb_state;

/* "queued", ... ; never NULL. */
const char *gb_state_str(gb_state s);
/* The state named s, or -1. */
int gb_state_parse(const char *s);
/* 1 for done, failed and cancelled. */
int gb_state_final(gb_state s);

/* A job row without its result. Times are "" where the row holds NULL. */
typedef struct gb_row {
	long long seq;                   /* insertion order: newest first = seq descending */
	char id[GB_ID_LEN + 1];          /* hex SHA-256 of the id input */
	char kind[32];                   /* "simulate", ... */
	gb_state state;                  /* current status */
	double progress;                 /* stored progress in [0, 1] */
	char created_at[GB_TIME_LEN];    /* RFC 3339 UTC, ms */
	char started_at[GB_TIME_LEN];    /* last claim, "" if never */
	char finished_at[GB_TIME_LEN];   /* end, "" if not ended */
	int attempts;                    /* claims since the last (re)submission */
	char *spec;                      /* canonical spec text (malloc'd), NULL if not loaded */
	char *error;                     /* problem JSON text (malloc'd), NULL if none */
	char owner[160];                 /* running outside the daemon: "mpi pid P on HOST";
					  * "" for none */
	char heartbeat_at[GB_TIME_LEN];  /* the owner's last heartbeat, "" for none */
} gb_row;

/* An owner of rows (see the top): a process outside the daemon. */
typedef struct gb_owner {
	char name[160];                  /* "<what> pid P on HOST" */
	char host[128];                  /* gethostname() */
	long pid;
	long long start;                 /* start time in clock ticks after boot
					  * (/proc/PID/stat field 22), -1 when unknown */
} gb_owner;

/* How often an owner refreshes its heartbeat, and how old a heartbeat makes the owner
 * lost (for an owner whose process a reader cannot look at). */
#define GB_STORE_HEARTBEAT_MS 5000
#define GB_STORE_STALE_MS 60000

/* This process as an owner: name "<what> pid P on HOST". 0, or -1 (no hostname). */
int gb_owner_self(gb_owner *o, const char *what);

/* Free what the row holds; the row may be reused. NULL is a no-op. */
void gb_row_clear(gb_row *r);

typedef struct gb_store gb_store;

/* Open (creating when needed) the database at path. On failure NULL with a message. */
gb_store *gb_store_new(const char *path, char *err, size_t errsize);
/* Close. NULL is a no-op. */
void gb_store_free(gb_store *s);
/* How long this connection waits for another writer (default 10 s). */
void gb_store_set_busy_ms(gb_store *s, int ms);
/* The message of the last GB_STORE_ERROR; never NULL. */
const char *gb_store_errmsg(const gb_store *s);
/* 1 when the last error was a full store (SQLITE_FULL: the disk, or the cap below). */
int gb_store_full(const gb_store *s);
/*
 * Cap this connection's database file at about bytes (0: no cap but the disk's), by
 * SQLite's max_page_count (a per-connection setting: every connection of the daemon
 * sets it). A write past it fails as a full disk would (gb_store_full), rolled back.
 */
int gb_store_set_max_bytes(gb_store *s, unsigned long long bytes);

/*
 * After the daemon died: of the rows left `running`, those named in crashed (the jobs
 * that were running when the process died of a fatal signal, server/crash.h) keep the
 * attempt their claim counted; the others were interrupted from outside (kill -9, a
 * reboot): their attempt is taken back and their interrupts counted instead. A row whose
 * attempts reached max_attempts, or whose interrupts reached max_interrupts, becomes
 * `failed` with a problem saying which; the other `running` rows go back to `queued`.
 * Counts go to *requeued and *failed (either may be NULL).
 */
int gb_store_recover(gb_store *s, int max_attempts, int max_interrupts,
		     const char (*crashed)[GB_ID_LEN + 1], size_t ncrashed, int *requeued,
		     int *failed);
/* Call fn(id, ctx) for every queued row, oldest first; stops early when fn != 0. */
int gb_store_each_queued(gb_store *s, int (*fn)(const char *id, void *ctx), void *ctx);

/* The row of id (with its spec when with_spec). NONE if there is none. */
int gb_store_get(gb_store *s, const char *id, int with_spec, gb_row *row);

/* What gb_store_submit did. */
typedef enum gb_submit {
	GB_SUBMIT_NEW,        /* a new queued row */
	GB_SUBMIT_REQUEUED,   /* a failed or cancelled row went back to queued */
	GB_SUBMIT_EXISTING    /* the row was queued, running or done: nothing changed */
} gb_submit;

/* Insert id as queued, or requeue it from failed/cancelled (attempts 0, error NULL),
 * in one IMMEDIATE transaction; *what says which happened. */
int gb_store_submit(gb_store *s, const char *id, const char *kind, const char *spec,
		    size_t spec_len, gb_submit *what);

/* queued -> running (started_at now, attempts + 1). OK with *spec (malloc'd canonical
 * text) and *attempts; NONE when the row is not queued (cancelled meanwhile, ...). */
int gb_store_claim(gb_store *s, const char *id, char **spec, int *attempts);
/* running -> st (done, failed or cancelled), finished_at now. For done: result bytes and
 * progress 1; otherwise error (problem JSON or NULL) and the progress reached. NONE if
 * the row was not running. */
int gb_store_finish(gb_store *s, const char *id, gb_state st, const char *result,
		    size_t len, const char *error, double progress);
/* running -> queued after a shutdown interrupted it: that attempt did not crash, so it
 * is not counted (attempts - 1), started_at NULL, progress 0. */
int gb_store_requeue(gb_store *s, const char *id);
/* from -> cancelled (finished_at now, error). NONE if the row is not in state from. */
int gb_store_cancel(gb_store *s, const char *id, gb_state from, const char *error);

/*
 * Up to limit rows, newest first, with seq < before (0: from the newest), filtered by
 * state (-1: any) and kind (NULL: any), without spec or result. *n rows are filled;
 * the caller clears each.
 */
int gb_store_list(gb_store *s, int state, const char *kind, long long before, int limit,
		  gb_row *rows, int *n);
/* Number of rows in each state. */
int gb_store_count(gb_store *s, long long counts[GB_STATE_COUNT]);

/* The state of id and, when done, its result bytes (*blob malloc'd, *len bytes; the
 * caller frees). NONE for an unknown id. */
int gb_store_result(gb_store *s, const char *id, gb_state *st, char **blob, size_t *len);
/* The result text of the done job id in the store file at path (opened and closed for
 * the call; malloc'd, *len bytes), or NULL: the from_job lookup of `gimbal run` and
 * `gimbal run --mpi` (a gb_result_lookup_fn with the path as its context). */
char *gb_store_lookup_done(const char *id, size_t *len, void *path);

/* Store a result computed outside the daemon (`gimbal run`): insert the row as done, or
 * turn an existing row that is not done into done. started_at is the start of the run. */
int gb_store_put_done(gb_store *s, const char *id, const char *kind, const char *spec,
		      size_t spec_len, const char *started_at, const char *result, size_t len);
/* The failure of a run outside the daemon (`gimbal run --mpi`: a failing unit, a lost
 * rank): insert the row as failed with error (problem JSON) and the progress reached, or
 * turn a failed or cancelled row, or the row owner owns (owner may be NULL), into that
 * (the owner cleared); a queued, running (a daemon's: it writes its own end, or another
 * owner's) or done row is left alone (NONE). The same run started again, or a submit,
 * goes on from the failed row as from any. */
int gb_store_put_failed(gb_store *s, const char *id, const char *kind, const char *spec,
			size_t spec_len, const char *started_at, const char *error,
			double progress, const gb_owner *owner);

/*
 * Take the row of id for owner o (after turning lost owners' rows failed): insert it, or
 * turn a queued, failed or cancelled row (or one o owns already), into `running` owned by
 * o, started_at started_at, progress 0, heartbeat now. OK when o owns it; NONE when it is
 * not taken, with *holder (may be NULL; its strings cleared by gb_row_clear) the row as it
 * is: done, or running under the daemon (owner "": a worker of its own, or its launcher,
 * whose run this may be) or under a live owner.
 */
int gb_store_own(gb_store *s, const char *id, const char *kind, const char *spec,
		 size_t spec_len, const char *started_at, const gb_owner *o, gb_row *holder);
/* The owner's heartbeat: heartbeat now and the progress reached, on the row o owns; NONE
 * when o does not own it (any more). */
int gb_store_heartbeat(gb_store *s, const char *id, const gb_owner *o, double progress);

/*
 * Task records of a distributed run (`gimbal run --mpi`, server/mpirun.c): a row per
 * finished task of job id with the SHA-256 of its output bytes (gb_job_run_unit) and the
 * bytes, committed one task at a time, so that a run killed midway and started again
 * redoes only the tasks without a row. The rows go once the job's result is stored.
 * gb_store_task_each calls fn for every row of id in task order (stops when fn != 0;
 * the bytes live until fn returns).
 */
int gb_store_task_put(gb_store *s, const char *id, size_t task, const char *hash,
		      const void *bytes, size_t len);
/* The same with the hash computed here (gb_hash_bytes of the bytes). */
int gb_store_task_record(gb_store *s, const char *id, size_t task, const void *bytes,
			 size_t len);
/* n rows (tasks[i], bytes[i] of lens[i]) in one transaction: all or none (one commit for
 * many short tasks, such as a basin job's settle tasks). */
int gb_store_task_record_many(gb_store *s, const char *id, size_t n, const size_t *tasks,
			      const void *const *bytes, const size_t *lens);
typedef int (*gb_store_task_fn)(size_t task, const char *hash, const void *bytes,
				size_t len, void *ctx);
int gb_store_task_each(gb_store *s, const char *id, gb_store_task_fn fn, void *ctx);
/* Rows of id so far (the progress of a run launched elsewhere). */
int gb_store_task_count(gb_store *s, const char *id, long long *n);
int gb_store_task_clear(gb_store *s, const char *id);

/*
 * The checkpoint of a long single-task job (an ihb continuation, a long simulate run:
 * api.h's gb_task_sink): one row per job, the last state its task kept (bytes of this
 * build, api/checkpoint.c) with their SHA-256, replaced by each newer one and dropped once
 * the job ends (done, failed, cancelled; a shutdown keeps it). gb_store_ckpt_get gives a
 * copy (*bytes malloc'd, *len bytes; free()), NONE when there is no row or its bytes do
 * not hash to its hash.
 */
int gb_store_ckpt_put(gb_store *s, const char *id, const void *bytes, size_t len);
int gb_store_ckpt_get(gb_store *s, const char *id, void **bytes, size_t *len);
int gb_store_ckpt_clear(gb_store *s, const char *id);

#endif
