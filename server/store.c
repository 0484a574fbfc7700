/*
 * store.c: the SQLite job table (see store.h for the state machine and threading).
 *
 * Durability: WAL with synchronous=FULL, so a COMMIT has reached the disk when it
 * returns, which is what lets the HTTP side promise a 202. Writes open with BEGIN
 * IMMEDIATE: taking the write lock up front means a writer waits (busy_timeout) instead
 * of failing with SQLITE_BUSY halfway through a read-then-write. Reads run outside any
 * transaction (each statement sees one snapshot). Statements are prepared per call:
 * a few microseconds against a disk sync, and no cache to invalidate.
 *
 * Results (up to about 100 MB for a simulate job of 10^6 points) move by incremental
 * blob I/O, so the store holds no copy of its own: a bound blob would be copied whole
 * into the row's record before the write, and sqlite3_column_blob assembles the whole
 * value from its overflow pages before the caller's copy. A write sets the column to
 * zeroblob(len) and writes the bytes into it in the same transaction; a read sizes the
 * buffer by length(result) (which reads no content) and reads into it, both inside one
 * snapshot.
 */
#include "server/store.h"

#include <errno.h>
#include <limits.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <unistd.h>

#include <sqlite3.h>

#include "api/api.h"

#define GB_STORE_BUSY_MS 10000

struct gb_store {
	sqlite3 *db;        /* the connection */
	char err[256];      /* message of the last error */
	int code;           /* SQLite's primary result code of the last error (0: none) */
	char host[128];     /* this host's name, for owned rows ("" unknown) */
	sqlite3_stmt *reap; /* gb_store_reap's query, prepared once (every read runs it) */
};

static const char *const gb_state_names[GB_STATE_COUNT] = {
	"queued", "running", "done", "failed", "cancelled"
};

static const char gb_store_schema[] =
	"CREATE TABLE IF NOT EXISTS jobs ("
	" seq INTEGER PRIMARY KEY AUTOINCREMENT,"
	" id TEXT NOT NULL UNIQUE,"
	" kind TEXT NOT NULL,"
	" spec TEXT NOT NULL,"
	" status TEXT NOT NULL CHECK (status IN"
	"  ('queued','running','done','failed','cancelled')),"
	" progress REAL NOT NULL DEFAULT 0,"
	" created_at TEXT NOT NULL,"
	" started_at TEXT,"
	" finished_at TEXT,"
	" attempts INTEGER NOT NULL DEFAULT 0,"
	" error TEXT,"
	" result BLOB,"
	" interrupts INTEGER NOT NULL DEFAULT 0,"
	" owner TEXT,"
	" owner_host TEXT,"
	" owner_pid INTEGER,"
	" owner_start INTEGER,"
	" heartbeat_at TEXT);"
	"CREATE INDEX IF NOT EXISTS jobs_status ON jobs(status, seq);"
	"CREATE INDEX IF NOT EXISTS jobs_kind ON jobs(kind, seq);"
	"CREATE TABLE IF NOT EXISTS tasks ("
	" job TEXT NOT NULL,"
	" task INTEGER NOT NULL,"
	" hash TEXT NOT NULL,"
	" output BLOB NOT NULL,"
	" finished_at TEXT NOT NULL,"
	" PRIMARY KEY (job, task));"
	"CREATE TABLE IF NOT EXISTS checkpoints ("
	" job TEXT PRIMARY KEY,"
	" hash TEXT NOT NULL,"
	" state BLOB NOT NULL,"
	" saved_at TEXT NOT NULL);";

/* The columns of an owned row, added to a store made before them (gb_store_migrate). */
static const char *const gb_owner_cols[][2] = {
	{ "owner", "TEXT" }, { "owner_host", "TEXT" }, { "owner_pid", "INTEGER" },
	{ "owner_start", "INTEGER" }, { "heartbeat_at", "TEXT" }
};

/* The columns gb_store_row reads, in its order. */
#define GB_ROW_COLS "seq, id, kind, status, progress, created_at, started_at, " \
		    "finished_at, attempts, error, owner, heartbeat_at"

const char *gb_state_str(gb_state s)
{
	return (s >= 0 && s < GB_STATE_COUNT) ? gb_state_names[s] : "unknown";
}

int gb_state_parse(const char *s)
{
	int i;

	for (i = 0; s != NULL && i < GB_STATE_COUNT; i++)
		if (strcmp(s, gb_state_names[i]) == 0)
			return i;
	return -1;
}

int gb_state_final(gb_state s)
{
	return s == GB_STATE_DONE || s == GB_STATE_FAILED || s == GB_STATE_CANCELLED;
}

void gb_row_clear(gb_row *r)
{
	if (r == NULL)
		return;
	free(r->spec);
	free(r->error);
	r->spec = NULL;
	r->error = NULL;
}

static int gb_store_fail(gb_store *s, const char *what)
{
	snprintf(s->err, sizeof s->err, "%.60s: %.180s", what, sqlite3_errmsg(s->db));
	s->code = sqlite3_errcode(s->db);
	return GB_STORE_ERROR;
}

const char *gb_store_errmsg(const gb_store *s)
{
	return s ? s->err : "no store";
}

static int gb_store_prep(gb_store *s, const char *sql, sqlite3_stmt **st)
{
	if (sqlite3_prepare_v2(s->db, sql, -1, st, NULL) != SQLITE_OK)
		return gb_store_fail(s, "prepare");
	return GB_STORE_OK;
}

static int gb_store_exec(gb_store *s, const char *sql)
{
	if (sqlite3_exec(s->db, sql, NULL, NULL, NULL) != SQLITE_OK)
		return gb_store_fail(s, sql);
	return GB_STORE_OK;
}

static int gb_store_begin(gb_store *s)
{
	return gb_store_exec(s, "BEGIN IMMEDIATE");
}

/* COMMIT when rc is OK or NONE (nothing matched is not an error), else ROLLBACK. */
static int gb_store_end(gb_store *s, int rc)
{
	if (rc != GB_STORE_ERROR && gb_store_exec(s, "COMMIT") == GB_STORE_OK)
		return rc;
	sqlite3_exec(s->db, "ROLLBACK", NULL, NULL, NULL);
	return GB_STORE_ERROR;
}

/* Run a bound write statement; OK when it changed a row, NONE when none matched. */
static int gb_store_step_write(gb_store *s, sqlite3_stmt *st)
{
	if (sqlite3_step(st) != SQLITE_DONE)
		return gb_store_fail(s, "write");
	return sqlite3_changes(s->db) > 0 ? GB_STORE_OK : GB_STORE_NONE;
}

int gb_store_full(const gb_store *s)
{
	return s != NULL && s->code == SQLITE_FULL;
}

int gb_store_set_max_bytes(gb_store *s, unsigned long long bytes)
{
	sqlite3_stmt *st = NULL;
	long long page = 0, pages;
	char sql[96];
	int rc;

	if (bytes == 0)
		return GB_STORE_OK;
	rc = gb_store_prep(s, "PRAGMA page_size", &st);
	if (rc != GB_STORE_OK)
		return rc;
	if (sqlite3_step(st) == SQLITE_ROW)
		page = sqlite3_column_int64(st, 0);
	sqlite3_finalize(st);
	if (page <= 0) {
		snprintf(s->err, sizeof s->err, "page_size: not known");
		return GB_STORE_ERROR;
	}
	/* At least one page; SQLite keeps the file's current size when that is larger. */
	pages = (long long)(bytes / (unsigned long long)page);
	snprintf(sql, sizeof sql, "PRAGMA max_page_count=%lld", pages > 0 ? pages : 1);
	return gb_store_exec(s, sql);
}

static char *gb_store_dup_col(sqlite3_stmt *st, int col)
{
	const unsigned char *t = sqlite3_column_text(st, col);
	return t ? strdup((const char *)t) : NULL;
}

static void gb_store_copy_col(sqlite3_stmt *st, int col, char *out, size_t size)
{
	const unsigned char *t = sqlite3_column_text(st, col);
	snprintf(out, size, "%s", t ? (const char *)t : "");
}

/* Fill row from the GB_ROW_COLS columns of st (and spec from column 12 if asked). */
static void gb_store_row(sqlite3_stmt *st, int with_spec, gb_row *r)
{
	int state;

	memset(r, 0, sizeof *r);
	r->seq = sqlite3_column_int64(st, 0);
	gb_store_copy_col(st, 1, r->id, sizeof r->id);
	gb_store_copy_col(st, 2, r->kind, sizeof r->kind);
	state = gb_state_parse((const char *)sqlite3_column_text(st, 3));
	r->state = state < 0 ? GB_STATE_FAILED : (gb_state)state;
	r->progress = sqlite3_column_double(st, 4);
	gb_store_copy_col(st, 5, r->created_at, sizeof r->created_at);
	gb_store_copy_col(st, 6, r->started_at, sizeof r->started_at);
	gb_store_copy_col(st, 7, r->finished_at, sizeof r->finished_at);
	r->attempts = sqlite3_column_int(st, 8);
	r->error = gb_store_dup_col(st, 9);
	gb_store_copy_col(st, 10, r->owner, sizeof r->owner);
	gb_store_copy_col(st, 11, r->heartbeat_at, sizeof r->heartbeat_at);
	if (with_spec)
		r->spec = gb_store_dup_col(st, 12);
}

/* ---- owners ---------------------------------------------------------------------------- */

/* State (field 3) and start time (field 22) of process pid from /proc/PID/stat; 0, or -1
 * when it cannot be read (no such process, no /proc, or hidden from this process). */
static int gb_proc_stat(long pid, char *state, long long *start)
{
	char path[64], buf[1024], *p;
	FILE *f;
	size_t n;
	int field;

	snprintf(path, sizeof path, "/proc/%ld/stat", pid);
	f = fopen(path, "r");
	if (f == NULL)
		return -1;
	n = fread(buf, 1, sizeof buf - 1, f);
	fclose(f);
	buf[n] = '\0';
	p = strrchr(buf, ')');     /* the command name may hold spaces and parentheses */
	if (p == NULL || p[1] != ' ')
		return -1;
	p += 2;
	*state = *p;
	for (field = 3; field < 22 && p != NULL; field++) {
		p = strchr(p, ' ');
		if (p != NULL)
			p++;
	}
	if (p == NULL)
		return -1;
	*start = strtoll(p, NULL, 10);
	return 0;
}

int gb_owner_self(gb_owner *o, const char *what)
{
	char state;

	memset(o, 0, sizeof *o);
	if (gethostname(o->host, sizeof o->host) != 0)
		return -1;
	o->host[sizeof o->host - 1] = '\0';
	o->pid = (long)getpid();
	if (gb_proc_stat(o->pid, &state, &o->start) != 0)
		o->start = -1;
	snprintf(o->name, sizeof o->name, "%.16s pid %ld on %.100s", what, o->pid, o->host);
	return 0;
}

/*
 * Is the owner of a row lost? 1 with why (a clause for the problem), or 0. On this host,
 * the process decides: gone (kill: ESRCH), a zombie, or another process under its pid
 * (its start time differs); when its /proc entry cannot be read (hidden), and for an
 * owner on another host, the heartbeat does: older than GB_STORE_STALE_MS (or missing).
 */
static int gb_owner_lost(const gb_store *s, const char *host, long pid, long long start,
			 const char *heartbeat, char *why, size_t size)
{
	int64_t hb = heartbeat != NULL ? gb_clock_parse_ms(heartbeat) : -1, age;

	if (host != NULL && s->host[0] != '\0' && strcmp(host, s->host) == 0 && pid > 0) {
		char state = '?';
		long long t = -1;

		if (kill((pid_t)pid, 0) != 0 && errno == ESRCH) {
			snprintf(why, size, "its process is gone");
			return 1;
		}
		if (gb_proc_stat(pid, &state, &t) == 0) {
			if (state == 'Z' || state == 'X') {
				snprintf(why, size, "its process is gone (a zombie)");
				return 1;
			}
			if (start >= 0 && t != start) {
				snprintf(why, size, "its process is gone (pid %ld is another "
					 "process now)", pid);
				return 1;
			}
			return 0;
		}
	}
	age = hb >= 0 ? gb_clock_wall_ms() - hb : -1;
	if (hb < 0 || age > GB_STORE_STALE_MS) {
		if (hb < 0)
			snprintf(why, size, "it recorded no heartbeat");
		else
			snprintf(why, size, "its last heartbeat (%s) is %.0f s old, more than "
				 "the %d s after which an owner on another host is taken for lost",
				 heartbeat, (double)age / 1000, GB_STORE_STALE_MS / 1000);
		return 1;
	}
	return 0;
}

/* The SET clause that ends a row's ownership. */
#define GB_DISOWN "owner=NULL, owner_host=NULL, owner_pid=NULL, owner_start=NULL, " \
		  "heartbeat_at=NULL"

#define GB_REAP_MAX 16   /* lost owners' rows turned failed by one read (the rest: next) */

/*
 * The owned rows whose owner is lost turned `failed` (see store.h), each with a problem
 * naming the owner, why it is taken for lost, what the store holds of its run and how
 * to go on. Inside the caller's IMMEDIATE transaction when in_txn, else in its own (only
 * when there is one to write). Errors are left for the next read (the rows still read
 * running); returns GB_STORE_ERROR only inside a transaction, whose caller rolls back.
 */
static int gb_store_reap(gb_store *s, int in_txn)
{
	struct {
		char id[GB_ID_LEN + 1], owner[160], why[200];
		long long start;
		double progress;
	} lost[GB_REAP_MAX];
	char now[GB_TIME_LEN];
	sqlite3_stmt *st = NULL;
	int n = 0, i, rc = GB_STORE_OK, step;

	if (s->reap == NULL &&
	    sqlite3_prepare_v3(s->db, "SELECT id, owner, owner_host, owner_pid, owner_start, "
			       "heartbeat_at, progress FROM jobs WHERE status='running' AND "
			       "owner IS NOT NULL", -1, SQLITE_PREPARE_PERSISTENT, &s->reap,
			       NULL) != SQLITE_OK)
		return in_txn ? gb_store_fail(s, "owners") : GB_STORE_OK;
	st = s->reap;
	while (n < GB_REAP_MAX && (step = sqlite3_step(st)) == SQLITE_ROW) {
		const char *host = (const char *)sqlite3_column_text(st, 2);
		const char *hb = (const char *)sqlite3_column_text(st, 5);
		long long start = sqlite3_column_type(st, 4) == SQLITE_NULL ? -1 :
				  sqlite3_column_int64(st, 4);

		if (!gb_owner_lost(s, host, (long)sqlite3_column_int64(st, 3), start, hb,
				   lost[n].why, sizeof lost[n].why))
			continue;
		gb_store_copy_col(st, 0, lost[n].id, sizeof lost[n].id);
		gb_store_copy_col(st, 1, lost[n].owner, sizeof lost[n].owner);
		lost[n].start = start;
		lost[n].progress = sqlite3_column_double(st, 6);
		n++;
	}
	sqlite3_reset(st);
	if (n == 0)
		return GB_STORE_OK;
	if (!in_txn && gb_store_begin(s) != GB_STORE_OK)
		return GB_STORE_OK;
	gb_clock_rfc3339(now);
	for (i = 0; i < n && rc == GB_STORE_OK; i++) {
		char instance[16 + GB_ID_LEN], *error;
		long long tasks = 0;
		gb_problem p;

		st = NULL;
		if (sqlite3_prepare_v2(s->db, "SELECT count(*) FROM tasks WHERE job=?1", -1, &st,
				       NULL) == SQLITE_OK) {
			sqlite3_bind_text(st, 1, lost[i].id, -1, SQLITE_STATIC);
			if (sqlite3_step(st) == SQLITE_ROW)
				tasks = sqlite3_column_int64(st, 0);
		}
		sqlite3_finalize(st);
		gb_problem_set(&p, 500, "job-failed", NULL, "", "the run outside the daemon that "
			       "owned the job (%s) was lost: %s. The store holds %lld finished "
			       "task%s of it (progress %.3f); the same command goes on from them, "
			       "or a POST of the same spec requeues the job (a failed row) for the "
			       "daemon", lost[i].owner, lost[i].why, tasks, tasks == 1 ? "" : "s",
			       lost[i].progress);
		snprintf(instance, sizeof instance, "/v1/jobs/%s", lost[i].id);
		error = gb_problem_json(&p, instance);
		st = NULL;
		rc = gb_store_prep(s, "UPDATE jobs SET status='failed', error=?2, finished_at=?3, "
				   GB_DISOWN " WHERE id=?1 AND status='running' AND owner=?4 AND "
				   "owner_start IS ?5", &st);
		if (rc == GB_STORE_OK) {
			sqlite3_bind_text(st, 1, lost[i].id, -1, SQLITE_STATIC);
			if (error != NULL)
				sqlite3_bind_text(st, 2, error, -1, SQLITE_STATIC);
			else
				sqlite3_bind_text(st, 2, "{\"status\":500}", -1, SQLITE_STATIC);
			sqlite3_bind_text(st, 3, now, -1, SQLITE_STATIC);
			sqlite3_bind_text(st, 4, lost[i].owner, -1, SQLITE_STATIC);
			if (lost[i].start >= 0)
				sqlite3_bind_int64(st, 5, lost[i].start);
			else
				sqlite3_bind_null(st, 5);
			if (gb_store_step_write(s, st) == GB_STORE_ERROR)
				rc = GB_STORE_ERROR;
		}
		sqlite3_finalize(st);
		free(error);
	}
	if (in_txn)
		return rc;
	gb_store_end(s, rc);
	return GB_STORE_OK;
}

/* A store made before the owner columns: add them (NULL: no owner), inside one IMMEDIATE
 * transaction, so that two processes opening an old file at once add them once. */
static int gb_store_migrate(gb_store *s)
{
	char sql[128];
	size_t i;
	int rc;

	for (i = 0; i < sizeof gb_owner_cols / sizeof gb_owner_cols[0]; i++) {
		snprintf(sql, sizeof sql, "SELECT %s FROM jobs LIMIT 0", gb_owner_cols[i][0]);
		if (sqlite3_exec(s->db, sql, NULL, NULL, NULL) != SQLITE_OK)
			break;
	}
	if (i == sizeof gb_owner_cols / sizeof gb_owner_cols[0])
		return GB_STORE_OK;
	rc = gb_store_begin(s);
	for (i = 0; rc == GB_STORE_OK && i < sizeof gb_owner_cols / sizeof gb_owner_cols[0];
	     i++) {
		snprintf(sql, sizeof sql, "SELECT %s FROM jobs LIMIT 0", gb_owner_cols[i][0]);
		if (sqlite3_exec(s->db, sql, NULL, NULL, NULL) == SQLITE_OK)
			continue;
		snprintf(sql, sizeof sql, "ALTER TABLE jobs ADD COLUMN %s %s",
			 gb_owner_cols[i][0], gb_owner_cols[i][1]);
		rc = gb_store_exec(s, sql);
	}
	return gb_store_end(s, rc);
}

void gb_store_set_busy_ms(gb_store *s, int ms)
{
	if (s != NULL)
		sqlite3_busy_timeout(s->db, ms);
}

gb_store *gb_store_new(const char *path, char *err, size_t errsize)
{
	gb_store *s = calloc(1, sizeof *s);
	int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX;

	if (s == NULL) {
		snprintf(err, errsize, "out of memory");
		return NULL;
	}
	if (sqlite3_open_v2(path, &s->db, flags, NULL) != SQLITE_OK) {
		snprintf(err, errsize, "cannot open %s: %s", path,
			 s->db ? sqlite3_errmsg(s->db) : "out of memory");
		goto fail;
	}
	sqlite3_busy_timeout(s->db, GB_STORE_BUSY_MS);
	if (gb_store_exec(s, "PRAGMA journal_mode=WAL") != GB_STORE_OK ||
	    gb_store_exec(s, "PRAGMA synchronous=FULL") != GB_STORE_OK ||
	    gb_store_begin(s) != GB_STORE_OK ||
	    gb_store_end(s, gb_store_exec(s, gb_store_schema)) != GB_STORE_OK) {
		snprintf(err, errsize, "%s: %s", path, s->err);
		goto fail;
	}
	/* a store made before the interrupts column: add it (0 for every row) */
	if (sqlite3_exec(s->db, "SELECT interrupts FROM jobs LIMIT 0", NULL, NULL, NULL) !=
		    SQLITE_OK &&
	    gb_store_exec(s, "ALTER TABLE jobs ADD COLUMN interrupts INTEGER NOT NULL "
			  "DEFAULT 0") != GB_STORE_OK) {
		snprintf(err, errsize, "%s: %s", path, s->err);
		goto fail;
	}
	if (gb_store_migrate(s) != GB_STORE_OK) {
		snprintf(err, errsize, "%s: %s", path, s->err);
		goto fail;
	}
	if (gethostname(s->host, sizeof s->host) != 0)
		s->host[0] = '\0';
	s->host[sizeof s->host - 1] = '\0';
	return s;
fail:
	gb_store_free(s);
	return NULL;
}

void gb_store_free(gb_store *s)
{
	if (s == NULL)
		return;
	sqlite3_finalize(s->reap);
	sqlite3_close(s->db);
	free(s);
}

/* Rows left running whose column reached limit: failed with the problem's detail. */
static int gb_store_fail_running(gb_store *s, const char *column, int limit, const char *detail,
				 int *nf)
{
	char problem[512], sql[160], now[GB_TIME_LEN];
	sqlite3_stmt *st = NULL;
	int rc;

	snprintf(sql, sizeof sql, "UPDATE jobs SET status='failed', error=?1, finished_at=?2 "
		 "WHERE status='running' AND owner IS NULL AND %s>=?3", column);
	snprintf(problem, sizeof problem,
		 "{\"type\":\"https://gimbal.invalid/problems/job-failed\","
		 "\"title\":\"Job failed\",\"status\":500,\"detail\":\"");
	snprintf(problem + strlen(problem), sizeof problem - strlen(problem), "%s\"}", detail);
	rc = gb_store_prep(s, sql, &st);
	if (rc != GB_STORE_OK)
		return rc;
	sqlite3_bind_text(st, 1, problem, -1, SQLITE_TRANSIENT);
	sqlite3_bind_text(st, 2, gb_clock_rfc3339(now), -1, SQLITE_TRANSIENT);
	sqlite3_bind_int(st, 3, limit);
	rc = gb_store_step_write(s, st) == GB_STORE_ERROR ? GB_STORE_ERROR : GB_STORE_OK;
	if (rc == GB_STORE_OK)
		*nf += sqlite3_changes(s->db);
	sqlite3_finalize(st);
	return rc;
}

int gb_store_recover(gb_store *s, int max_attempts, int max_interrupts,
		     const char (*crashed)[GB_ID_LEN + 1], size_t ncrashed, int *requeued,
		     int *failed)
{
	sqlite3_stmt *st = NULL;
	int rc = gb_store_begin(s), nf = 0, nq = 0;
	char detail_crash[128], detail_kill[256];
	size_t i;

	if (rc != GB_STORE_OK)
		return rc;
	rc = gb_store_reap(s, 1);   /* lost owners' rows failed; live ones are not ours */
	if (rc != GB_STORE_OK)
		return gb_store_end(s, rc);
	snprintf(detail_crash, sizeof detail_crash,
		 "the job crashed the worker %d times; it is not retried", max_attempts);
	snprintf(detail_kill, sizeof detail_kill,
		 "the daemon was killed %d times while it ran the job, with no crash recorded "
		 "(killed from outside: an operator, a supervisor, the OOM killer); it is not "
		 "retried", max_interrupts);
	/* every run left running was interrupted from outside, unless the record names it */
	rc = gb_store_exec(s, "UPDATE jobs SET attempts=MAX(attempts-1, 0), "
			   "interrupts=interrupts+1 WHERE status='running' AND owner IS NULL");
	for (i = 0; rc == GB_STORE_OK && i < ncrashed; i++) {
		rc = gb_store_prep(s, "UPDATE jobs SET attempts=attempts+1, "
				   "interrupts=MAX(interrupts-1, 0) WHERE id=?1 AND "
				   "status='running' AND owner IS NULL", &st);
		if (rc != GB_STORE_OK)
			break;
		sqlite3_bind_text(st, 1, crashed[i], -1, SQLITE_TRANSIENT);
		if (gb_store_step_write(s, st) == GB_STORE_ERROR)
			rc = GB_STORE_ERROR;
		sqlite3_finalize(st);
		st = NULL;
	}
	if (rc == GB_STORE_OK)
		rc = gb_store_fail_running(s, "attempts", max_attempts, detail_crash, &nf);
	if (rc == GB_STORE_OK)
		rc = gb_store_fail_running(s, "interrupts", max_interrupts, detail_kill, &nf);
	if (rc == GB_STORE_OK) {
		rc = gb_store_exec(s, "UPDATE jobs SET status='queued', started_at=NULL, "
				   "progress=0 WHERE status='running' AND owner IS NULL");
		nq = sqlite3_changes(s->db);
	}
	rc = gb_store_end(s, rc);
	if (requeued)
		*requeued = nq;
	if (failed)
		*failed = nf;
	return rc;
}

int gb_store_each_queued(gb_store *s, int (*fn)(const char *id, void *ctx), void *ctx)
{
	sqlite3_stmt *st = NULL;
	int rc = gb_store_prep(s, "SELECT id FROM jobs WHERE status='queued' ORDER BY seq",
			       &st), step;

	if (rc != GB_STORE_OK)
		return rc;
	while ((step = sqlite3_step(st)) == SQLITE_ROW)
		if (fn((const char *)sqlite3_column_text(st, 0), ctx) != 0)
			break;
	if (step != SQLITE_ROW && step != SQLITE_DONE)
		rc = gb_store_fail(s, "list queued");
	sqlite3_finalize(st);
	return rc;
}

int gb_store_get(gb_store *s, const char *id, int with_spec, gb_row *row)
{
	sqlite3_stmt *st = NULL;
	int rc, step;

	gb_store_reap(s, 0);
	rc = gb_store_prep(s, with_spec ? "SELECT " GB_ROW_COLS ", spec FROM jobs WHERE id=?1"
				 : "SELECT " GB_ROW_COLS " FROM jobs WHERE id=?1", &st);
	if (rc != GB_STORE_OK)
		return rc;
	sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
	step = sqlite3_step(st);
	if (step == SQLITE_ROW)
		gb_store_row(st, with_spec, row);
	else if (step == SQLITE_DONE)
		rc = GB_STORE_NONE;
	else
		rc = gb_store_fail(s, "get");
	sqlite3_finalize(st);
	return rc;
}

int gb_store_submit(gb_store *s, const char *id, const char *kind, const char *spec,
		    size_t spec_len, gb_submit *what)
{
	char now[GB_TIME_LEN];
	sqlite3_stmt *st = NULL;
	int rc = gb_store_begin(s);

	if (rc != GB_STORE_OK)
		return rc;
	*what = GB_SUBMIT_EXISTING;
	rc = gb_store_reap(s, 1);   /* a lost owner's row reads failed: requeued below */
	if (rc != GB_STORE_OK)
		goto done;
	rc = gb_store_prep(s, "INSERT INTO jobs (id, kind, spec, status, created_at) "
			   "VALUES (?1, ?2, ?3, 'queued', ?4) ON CONFLICT(id) DO NOTHING", &st);
	if (rc != GB_STORE_OK)
		goto done;
	sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
	sqlite3_bind_text(st, 2, kind, -1, SQLITE_STATIC);
	sqlite3_bind_text(st, 3, spec, (int)spec_len, SQLITE_STATIC);
	sqlite3_bind_text(st, 4, gb_clock_rfc3339(now), -1, SQLITE_STATIC);
	rc = gb_store_step_write(s, st);
	if (rc == GB_STORE_OK)
		*what = GB_SUBMIT_NEW;
	if (rc != GB_STORE_NONE)
		goto done;
	sqlite3_finalize(st);
	st = NULL;
	rc = gb_store_prep(s, "UPDATE jobs SET status='queued', attempts=0, interrupts=0, error=NULL, "
			   "progress=0, started_at=NULL, finished_at=NULL WHERE id=?1 AND "
			   "status IN ('failed','cancelled')", &st);
	if (rc != GB_STORE_OK)
		goto done;
	sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
	rc = gb_store_step_write(s, st);
	if (rc == GB_STORE_OK)
		*what = GB_SUBMIT_REQUEUED;
	if (rc == GB_STORE_NONE)
		rc = GB_STORE_OK;
done:
	sqlite3_finalize(st);
	return gb_store_end(s, rc);
}

int gb_store_claim(gb_store *s, const char *id, char **spec, int *attempts)
{
	char now[GB_TIME_LEN];
	sqlite3_stmt *st = NULL;
	int rc = gb_store_begin(s);

	*spec = NULL;
	if (rc != GB_STORE_OK)
		return rc;
	rc = gb_store_prep(s, "UPDATE jobs SET status='running', started_at=?2, progress=0, "
			   "attempts=attempts+1 WHERE id=?1 AND status='queued' "
			   "RETURNING spec, attempts", &st);
	if (rc != GB_STORE_OK)
		goto done;
	sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
	sqlite3_bind_text(st, 2, gb_clock_rfc3339(now), -1, SQLITE_STATIC);
	switch (sqlite3_step(st)) {
	case SQLITE_ROW:
		*spec = gb_store_dup_col(st, 0);
		*attempts = sqlite3_column_int(st, 1);
		rc = *spec ? GB_STORE_OK : GB_STORE_ERROR;
		if (rc == GB_STORE_ERROR)
			snprintf(s->err, sizeof s->err, "claim: out of memory");
		else if (sqlite3_step(st) != SQLITE_DONE)
			rc = gb_store_fail(s, "claim");
		break;
	case SQLITE_DONE:
		rc = GB_STORE_NONE;
		break;
	default:
		rc = gb_store_fail(s, "claim");
	}
done:
	sqlite3_finalize(st);
	rc = gb_store_end(s, rc);
	if (rc != GB_STORE_OK) {
		free(*spec);
		*spec = NULL;
	}
	return rc;
}

/* Bind ?col to zeroblob(len), the room gb_store_fill writes the bytes into. */
static int gb_store_bind_room(gb_store *s, sqlite3_stmt *st, int col, size_t len)
{
	if (sqlite3_bind_zeroblob64(st, col, len) != SQLITE_OK)
		return gb_store_fail(s, "result");
	return GB_STORE_OK;
}

/* The result bytes into the zeroblob of id's row (inside the caller's transaction). */
static int gb_store_fill(gb_store *s, const char *id, const char *result, size_t len)
{
	sqlite3_stmt *st = NULL;
	sqlite3_blob *b = NULL;
	int rc;

	if (len == 0)
		return GB_STORE_OK;
	if (len > INT_MAX) {
		snprintf(s->err, sizeof s->err, "result: %zu bytes is too big", len);
		return GB_STORE_ERROR;
	}
	rc = gb_store_prep(s, "SELECT seq FROM jobs WHERE id=?1", &st);
	if (rc != GB_STORE_OK)
		return rc;
	sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
	if (sqlite3_step(st) != SQLITE_ROW ||
	    sqlite3_blob_open(s->db, "main", "jobs", "result", sqlite3_column_int64(st, 0), 1,
			      &b) != SQLITE_OK ||
	    sqlite3_blob_write(b, result, (int)len, 0) != SQLITE_OK)
		rc = gb_store_fail(s, "result");
	if (sqlite3_blob_close(b) != SQLITE_OK && rc == GB_STORE_OK)
		rc = gb_store_fail(s, "result");
	sqlite3_finalize(st);
	return rc;
}

int gb_store_finish(gb_store *s, const char *id, gb_state state, const char *result,
		    size_t len, const char *error, double progress)
{
	char now[GB_TIME_LEN];
	sqlite3_stmt *st = NULL;
	int rc = gb_store_begin(s);

	if (rc != GB_STORE_OK)
		return rc;
	rc = gb_store_prep(s, "UPDATE jobs SET status=?2, finished_at=?3, result=?4, "
			   "error=?5, progress=CASE WHEN ?2='done' THEN 1 ELSE ?6 END "
			   "WHERE id=?1 AND status='running' AND owner IS NULL", &st);
	if (rc != GB_STORE_OK)
		goto done;
	sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
	sqlite3_bind_text(st, 2, gb_state_str(state), -1, SQLITE_STATIC);
	sqlite3_bind_text(st, 3, gb_clock_rfc3339(now), -1, SQLITE_STATIC);
	if (state == GB_STATE_DONE)
		rc = gb_store_bind_room(s, st, 4, len);
	else
		sqlite3_bind_null(st, 4);
	if (error != NULL)
		sqlite3_bind_text(st, 5, error, -1, SQLITE_STATIC);
	else
		sqlite3_bind_null(st, 5);
	sqlite3_bind_double(st, 6, progress >= 0 && progress <= 1 ? progress : 0);
	if (rc == GB_STORE_OK)
		rc = gb_store_step_write(s, st);
	if (rc == GB_STORE_OK && state == GB_STATE_DONE)
		rc = gb_store_fill(s, id, result, len);
done:
	sqlite3_finalize(st);
	return gb_store_end(s, rc);
}

/* One conditional write of a single id inside its own IMMEDIATE transaction. The
 * statement binds ?1 = id and optionally ?2 = text2 and ?3 = now. */
static int gb_store_write_id(gb_store *s, const char *sql, const char *id,
			     const char *text2)
{
	char now[GB_TIME_LEN];
	sqlite3_stmt *st = NULL;
	int rc = gb_store_begin(s);

	if (rc != GB_STORE_OK)
		return rc;
	rc = gb_store_prep(s, sql, &st);
	if (rc != GB_STORE_OK)
		goto done;
	sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
	if (sqlite3_bind_parameter_count(st) >= 2) {
		if (text2 != NULL)
			sqlite3_bind_text(st, 2, text2, -1, SQLITE_STATIC);
		else
			sqlite3_bind_null(st, 2);
	}
	if (sqlite3_bind_parameter_count(st) >= 3)
		sqlite3_bind_text(st, 3, gb_clock_rfc3339(now), -1, SQLITE_STATIC);
	rc = gb_store_step_write(s, st);
done:
	sqlite3_finalize(st);
	return gb_store_end(s, rc);
}

int gb_store_requeue(gb_store *s, const char *id)
{
	return gb_store_write_id(s, "UPDATE jobs SET status='queued', started_at=NULL, "
				 "progress=0, attempts=MAX(attempts-1, 0) "
				 "WHERE id=?1 AND status='running' AND owner IS NULL", id, NULL);
}

int gb_store_cancel(gb_store *s, const char *id, gb_state from, const char *error)
{
	if (from == GB_STATE_QUEUED)
		return gb_store_write_id(s, "UPDATE jobs SET status='cancelled', error=?2, "
					 "finished_at=?3 WHERE id=?1 AND status='queued'",
					 id, error);
	if (from == GB_STATE_RUNNING)
		return gb_store_write_id(s, "UPDATE jobs SET status='cancelled', error=?2, "
					 "finished_at=?3 WHERE id=?1 AND status='running' AND "
					 "owner IS NULL", id, error);
	return GB_STORE_NONE;
}

int gb_store_list(gb_store *s, int state, const char *kind, long long before, int limit,
		  gb_row *rows, int *n)
{
	sqlite3_stmt *st = NULL;
	int rc, step = SQLITE_DONE;

	*n = 0;
	gb_store_reap(s, 0);
	rc = gb_store_prep(s, "SELECT " GB_ROW_COLS " FROM jobs WHERE (?1 IS NULL OR "
			   "status=?1) AND (?2 IS NULL OR kind=?2) AND (?3 = 0 OR seq < ?3) "
			   "ORDER BY seq DESC LIMIT ?4", &st);
	if (rc != GB_STORE_OK)
		return rc;
	if (state >= 0)
		sqlite3_bind_text(st, 1, gb_state_str((gb_state)state), -1, SQLITE_STATIC);
	if (kind != NULL)
		sqlite3_bind_text(st, 2, kind, -1, SQLITE_STATIC);
	sqlite3_bind_int64(st, 3, before);
	sqlite3_bind_int(st, 4, limit);
	while (*n < limit && (step = sqlite3_step(st)) == SQLITE_ROW)
		gb_store_row(st, 0, &rows[(*n)++]);
	if (*n < limit && step != SQLITE_DONE)
		rc = gb_store_fail(s, "list");
	sqlite3_finalize(st);
	return rc;
}

int gb_store_count(gb_store *s, long long counts[GB_STATE_COUNT])
{
	sqlite3_stmt *st = NULL;
	int rc = gb_store_reap(s, 0), step, i;

	for (i = 0; i < GB_STATE_COUNT; i++)
		counts[i] = 0;
	rc = gb_store_prep(s, "SELECT status, count(*) FROM jobs GROUP BY status", &st);
	if (rc != GB_STORE_OK)
		return rc;
	while ((step = sqlite3_step(st)) == SQLITE_ROW) {
		i = gb_state_parse((const char *)sqlite3_column_text(st, 0));
		if (i >= 0)
			counts[i] = sqlite3_column_int64(st, 1);
	}
	if (step != SQLITE_DONE)
		rc = gb_store_fail(s, "count");
	sqlite3_finalize(st);
	return rc;
}

/* The len bytes of rowid's result into *blob (malloc'd, NUL-terminated). */
static int gb_store_read(gb_store *s, sqlite3_int64 rowid, size_t len, char **blob)
{
	sqlite3_blob *b = NULL;
	int rc = GB_STORE_OK;

	*blob = malloc(len + 1);
	if (*blob == NULL) {
		snprintf(s->err, sizeof s->err, "result: out of memory");
		return GB_STORE_ERROR;
	}
	if (len > 0 && (len > INT_MAX ||
			sqlite3_blob_open(s->db, "main", "jobs", "result", rowid, 0, &b) !=
			SQLITE_OK || sqlite3_blob_read(b, *blob, (int)len, 0) != SQLITE_OK))
		rc = gb_store_fail(s, "result");
	sqlite3_blob_close(b);
	(*blob)[len] = '\0';
	if (rc != GB_STORE_OK) {
		free(*blob);
		*blob = NULL;
	}
	return rc;
}

int gb_store_result(gb_store *s, const char *id, gb_state *state, char **blob, size_t *len)
{
	sqlite3_stmt *st = NULL;
	sqlite3_int64 rowid = 0;
	int rc, step, i;

	*blob = NULL;
	*len = 0;
	gb_store_reap(s, 0);
	rc = gb_store_exec(s, "BEGIN");  /* one snapshot for the row and its bytes */
	if (rc != GB_STORE_OK)
		return rc;
	rc = gb_store_prep(s, "SELECT status, seq, CASE WHEN status='done' THEN "
			   "length(result) END FROM jobs WHERE id=?1", &st);
	if (rc != GB_STORE_OK)
		goto done;
	sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
	step = sqlite3_step(st);
	if (step == SQLITE_DONE) {
		rc = GB_STORE_NONE;
		goto done;
	}
	if (step != SQLITE_ROW) {
		rc = gb_store_fail(s, "result");
		goto done;
	}
	i = gb_state_parse((const char *)sqlite3_column_text(st, 0));
	*state = i < 0 ? GB_STATE_FAILED : (gb_state)i;
	rowid = sqlite3_column_int64(st, 1);
	*len = (size_t)sqlite3_column_int64(st, 2);
	if (*state == GB_STATE_DONE)
		rc = gb_store_read(s, rowid, *len, blob);
done:
	sqlite3_finalize(st);
	rc = gb_store_end(s, rc);
	if (rc == GB_STORE_ERROR) {
		free(*blob);
		*blob = NULL;
		*len = 0;
	}
	return rc;
}

/* ?1 .. ?5 of a finished job's row (gb_store_put_done, gb_store_put_failed): id, kind,
 * spec, started_at and now as finished_at; now is the buffer the text is written into. */
static void gb_store_bind_finished(sqlite3_stmt *st, const char *id, const char *kind,
				   const char *spec, size_t spec_len, const char *started_at,
				   char *now)
{
	sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
	sqlite3_bind_text(st, 2, kind, -1, SQLITE_STATIC);
	sqlite3_bind_text(st, 3, spec, (int)spec_len, SQLITE_STATIC);
	sqlite3_bind_text(st, 4, started_at, -1, SQLITE_STATIC);
	sqlite3_bind_text(st, 5, gb_clock_rfc3339(now), -1, SQLITE_STATIC);
}

int gb_store_put_done(gb_store *s, const char *id, const char *kind, const char *spec,
		      size_t spec_len, const char *started_at, const char *result, size_t len)
{
	char now[GB_TIME_LEN];
	sqlite3_stmt *st = NULL;
	int rc = gb_store_begin(s);

	if (rc != GB_STORE_OK)
		return rc;
	rc = gb_store_prep(s, "INSERT INTO jobs (id, kind, spec, status, progress, created_at,"
			   " started_at, finished_at, attempts, result) VALUES (?1, ?2, ?3, "
			   "'done', 1, ?4, ?4, ?5, 1, ?6) ON CONFLICT(id) DO UPDATE SET "
			   "status='done', progress=1, started_at=excluded.started_at, "
			   "finished_at=excluded.finished_at, error=NULL, result=excluded.result, "
			   GB_DISOWN " WHERE status<>'done'", &st);
	if (rc != GB_STORE_OK)
		goto done;
	gb_store_bind_finished(st, id, kind, spec, spec_len, started_at, now);
	rc = gb_store_bind_room(s, st, 6, len);
	if (rc == GB_STORE_OK)
		rc = gb_store_step_write(s, st);
	if (rc == GB_STORE_OK)
		rc = gb_store_fill(s, id, result, len);
	else if (rc == GB_STORE_NONE)
		rc = GB_STORE_OK;  /* already done: the stored bytes stand */
done:
	sqlite3_finalize(st);
	return gb_store_end(s, rc);
}

/* Bind the owner o at ?name and ?name+1 (name, start) of a WHERE "owner=?a AND
 * owner_start IS ?b"; NULL binds nothing (matches no row). */
static void gb_store_bind_owner(sqlite3_stmt *st, int col, const gb_owner *o)
{
	if (o == NULL)
		return;
	sqlite3_bind_text(st, col, o->name, -1, SQLITE_STATIC);
	if (o->start >= 0)
		sqlite3_bind_int64(st, col + 1, o->start);
}

int gb_store_put_failed(gb_store *s, const char *id, const char *kind, const char *spec,
			size_t spec_len, const char *started_at, const char *error,
			double progress, const gb_owner *owner)
{
	char now[GB_TIME_LEN];
	sqlite3_stmt *st = NULL;
	int rc = gb_store_begin(s);

	if (rc != GB_STORE_OK)
		return rc;
	rc = gb_store_prep(s, "INSERT INTO jobs (id, kind, spec, status, progress, created_at,"
			   " started_at, finished_at, attempts, error) VALUES (?1, ?2, ?3, "
			   "'failed', ?7, ?4, ?4, ?5, 1, ?6) ON CONFLICT(id) DO UPDATE SET "
			   "status='failed', progress=excluded.progress, "
			   "started_at=excluded.started_at, finished_at=excluded.finished_at, "
			   "error=excluded.error, result=NULL, attempts=attempts+1, "
			   GB_DISOWN " WHERE status IN ('failed','cancelled') OR "
			   "(status='running' AND owner=?8 AND owner_start IS ?9)", &st);
	if (rc != GB_STORE_OK)
		goto done;
	gb_store_bind_finished(st, id, kind, spec, spec_len, started_at, now);
	sqlite3_bind_text(st, 6, error, -1, SQLITE_STATIC);
	sqlite3_bind_double(st, 7, progress >= 0 && progress <= 1 ? progress : 0);
	gb_store_bind_owner(st, 8, owner);
	rc = gb_store_step_write(s, st);
done:
	sqlite3_finalize(st);
	return gb_store_end(s, rc);
}

int gb_store_own(gb_store *s, const char *id, const char *kind, const char *spec,
		 size_t spec_len, const char *started_at, const gb_owner *o, gb_row *holder)
{
	char now[GB_TIME_LEN];
	sqlite3_stmt *st = NULL;
	int rc = gb_store_begin(s);

	if (holder != NULL)
		memset(holder, 0, sizeof *holder);
	if (rc != GB_STORE_OK)
		return rc;
	rc = gb_store_reap(s, 1);
	if (rc != GB_STORE_OK)
		goto done;
	rc = gb_store_prep(s, "INSERT INTO jobs (id, kind, spec, status, progress, created_at,"
			   " started_at, attempts, owner, owner_host, owner_pid, owner_start, "
			   "heartbeat_at) VALUES (?1, ?2, ?3, 'running', 0, ?5, ?4, 1, ?6, ?7, ?8, "
			   "?9, ?5) ON CONFLICT(id) DO UPDATE SET status='running', progress=0, "
			   "started_at=excluded.started_at, finished_at=NULL, error=NULL, "
			   "result=NULL, attempts=attempts+1, owner=excluded.owner, "
			   "owner_host=excluded.owner_host, owner_pid=excluded.owner_pid, "
			   "owner_start=excluded.owner_start, heartbeat_at=excluded.heartbeat_at "
			   "WHERE status IN ('queued','failed','cancelled') OR (status='running' "
			   "AND owner=excluded.owner AND owner_start IS excluded.owner_start)", &st);
	if (rc != GB_STORE_OK)
		goto done;
	gb_store_bind_finished(st, id, kind, spec, spec_len, started_at, now);
	sqlite3_bind_text(st, 6, o->name, -1, SQLITE_STATIC);
	sqlite3_bind_text(st, 7, o->host, -1, SQLITE_STATIC);
	sqlite3_bind_int64(st, 8, o->pid);
	if (o->start >= 0)
		sqlite3_bind_int64(st, 9, o->start);
	rc = gb_store_step_write(s, st);
	sqlite3_finalize(st);
	st = NULL;
	if (rc != GB_STORE_NONE || holder == NULL)
		goto done;
	rc = gb_store_prep(s, "SELECT " GB_ROW_COLS " FROM jobs WHERE id=?1", &st);
	if (rc != GB_STORE_OK)
		goto done;
	sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
	if (sqlite3_step(st) == SQLITE_ROW)
		gb_store_row(st, 0, holder);
	else
		rc = gb_store_fail(s, "own");
	if (rc != GB_STORE_ERROR)
		rc = GB_STORE_NONE;
done:
	sqlite3_finalize(st);
	rc = gb_store_end(s, rc);
	if (rc == GB_STORE_ERROR && holder != NULL)
		gb_row_clear(holder);
	return rc;
}

int gb_store_heartbeat(gb_store *s, const char *id, const gb_owner *o, double progress)
{
	char now[GB_TIME_LEN];
	sqlite3_stmt *st = NULL;
	int rc = gb_store_begin(s);

	if (rc != GB_STORE_OK)
		return rc;
	rc = gb_store_prep(s, "UPDATE jobs SET heartbeat_at=?2, progress=?3 WHERE id=?1 AND "
			   "status='running' AND owner=?4 AND owner_start IS ?5", &st);
	if (rc == GB_STORE_OK) {
		sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
		sqlite3_bind_text(st, 2, gb_clock_rfc3339(now), -1, SQLITE_STATIC);
		sqlite3_bind_double(st, 3, progress >= 0 && progress <= 1 ? progress : 0);
		gb_store_bind_owner(st, 4, o);
		rc = gb_store_step_write(s, st);
	}
	sqlite3_finalize(st);
	return gb_store_end(s, rc);
}

/* ---- task records of distributed runs ------------------------------------------- */

int gb_store_task_put(gb_store *s, const char *id, size_t task, const char *hash,
		      const void *bytes, size_t len)
{
	char now[GB_TIME_LEN];
	sqlite3_stmt *st = NULL;
	int rc;

	if (len > INT_MAX) {
		snprintf(s->err, sizeof s->err, "task output of %zu bytes is too large", len);
		return GB_STORE_ERROR;
	}
	rc = gb_store_begin(s);
	if (rc != GB_STORE_OK)
		return rc;
	rc = gb_store_prep(s, "INSERT OR REPLACE INTO tasks (job, task, hash, output, "
			   "finished_at) VALUES (?1, ?2, ?3, ?4, ?5)", &st);
	if (rc == GB_STORE_OK) {
		sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
		sqlite3_bind_int64(st, 2, (sqlite3_int64)task);
		sqlite3_bind_text(st, 3, hash, -1, SQLITE_STATIC);
		sqlite3_bind_blob(st, 4, len ? bytes : "", (int)len, SQLITE_STATIC);
		sqlite3_bind_text(st, 5, gb_clock_rfc3339(now), -1, SQLITE_STATIC);
		rc = gb_store_step_write(s, st);
	}
	sqlite3_finalize(st);
	return gb_store_end(s, rc);
}

int gb_store_task_each(gb_store *s, const char *id, gb_store_task_fn fn, void *ctx)
{
	sqlite3_stmt *st = NULL;
	int rc = gb_store_prep(s, "SELECT task, hash, output FROM tasks WHERE job=?1 "
			       "ORDER BY task", &st);
	int step;

	if (rc != GB_STORE_OK)
		return rc;
	sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
	while ((step = sqlite3_step(st)) == SQLITE_ROW) {
		sqlite3_int64 task = sqlite3_column_int64(st, 0);
		const char *hash = (const char *)sqlite3_column_text(st, 1);
		const void *out = sqlite3_column_blob(st, 2);
		size_t len = (size_t)sqlite3_column_bytes(st, 2);

		if (task < 0 || hash == NULL)
			continue;
		if (fn((size_t)task, hash, out, len, ctx) != 0)
			break;
	}
	if (step != SQLITE_ROW && step != SQLITE_DONE)
		rc = gb_store_fail(s, "read tasks");
	sqlite3_finalize(st);
	return rc;
}

int gb_store_task_count(gb_store *s, const char *id, long long *n)
{
	sqlite3_stmt *st = NULL;
	int rc = gb_store_prep(s, "SELECT count(*) FROM tasks WHERE job=?1", &st);

	*n = 0;
	if (rc != GB_STORE_OK)
		return rc;
	sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
	if (sqlite3_step(st) == SQLITE_ROW)
		*n = sqlite3_column_int64(st, 0);
	else
		rc = gb_store_fail(s, "count tasks");
	sqlite3_finalize(st);
	return rc;
}

/* The rows of job id in a table keyed by job (sql: its DELETE, ?1 the id), in a
 * transaction of their own; none is not an error. */
static int gb_store_delete_job(gb_store *s, const char *sql, const char *id)
{
	sqlite3_stmt *st = NULL;
	int rc = gb_store_begin(s);

	if (rc != GB_STORE_OK)
		return rc;
	rc = gb_store_prep(s, sql, &st);
	if (rc == GB_STORE_OK) {
		sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
		rc = gb_store_step_write(s, st);
		if (rc == GB_STORE_NONE)
			rc = GB_STORE_OK;
	}
	sqlite3_finalize(st);
	return gb_store_end(s, rc);
}

int gb_store_task_clear(gb_store *s, const char *id)
{
	return gb_store_delete_job(s, "DELETE FROM tasks WHERE job=?1", id);
}

char *gb_store_lookup_done(const char *id, size_t *len, void *path)
{
	char err[256];
	gb_store *store = gb_store_new(path, err, sizeof err);
	char *blob = NULL;
	gb_state st;

	if (store == NULL)
		return NULL;
	if (gb_store_result(store, id, &st, &blob, len) != GB_STORE_OK || st != GB_STATE_DONE) {
		free(blob);
		blob = NULL;
	}
	gb_store_free(store);
	return blob;
}

int gb_store_task_record(gb_store *s, const char *id, size_t task, const void *bytes,
			 size_t len)
{
	char hash[GB_ID_LEN + 1];

	if (gb_hash_bytes(bytes, len, hash) != 0) {
		snprintf(s->err, sizeof s->err, "task %zu: cannot hash its output", task);
		return GB_STORE_ERROR;
	}
	return gb_store_task_put(s, id, task, hash, bytes, len);
}

int gb_store_task_record_many(gb_store *s, const char *id, size_t n, const size_t *tasks,
			      const void *const *bytes, const size_t *lens)
{
	char now[GB_TIME_LEN], hash[GB_ID_LEN + 1];
	sqlite3_stmt *st = NULL;
	size_t i;
	int rc;

	for (i = 0; i < n; i++)
		if (lens[i] > INT_MAX) {
			snprintf(s->err, sizeof s->err, "task output of %zu bytes is too large",
				 lens[i]);
			return GB_STORE_ERROR;
		}
	rc = gb_store_begin(s);
	if (rc != GB_STORE_OK)
		return rc;
	rc = gb_store_prep(s, "INSERT OR REPLACE INTO tasks (job, task, hash, output, "
			   "finished_at) VALUES (?1, ?2, ?3, ?4, ?5)", &st);
	gb_clock_rfc3339(now);
	for (i = 0; i < n && rc == GB_STORE_OK; i++) {
		if (gb_hash_bytes(bytes[i], lens[i], hash) != 0) {
			snprintf(s->err, sizeof s->err, "task %zu: cannot hash its output",
				 tasks[i]);
			rc = GB_STORE_ERROR;
			break;
		}
		sqlite3_reset(st);
		sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
		sqlite3_bind_int64(st, 2, (sqlite3_int64)tasks[i]);
		sqlite3_bind_text(st, 3, hash, -1, SQLITE_STATIC);
		sqlite3_bind_blob(st, 4, lens[i] ? bytes[i] : "", (int)lens[i], SQLITE_STATIC);
		sqlite3_bind_text(st, 5, now, -1, SQLITE_STATIC);
		rc = gb_store_step_write(s, st);
	}
	sqlite3_finalize(st);
	return gb_store_end(s, rc);
}

/* ---- checkpoints of a long single-task job ------------------------------------------ */

int gb_store_ckpt_put(gb_store *s, const char *id, const void *bytes, size_t len)
{
	char now[GB_TIME_LEN], hash[GB_ID_LEN + 1];
	sqlite3_stmt *st = NULL;
	int rc;

	if (len > INT_MAX) {
		snprintf(s->err, sizeof s->err, "checkpoint of %zu bytes is too large", len);
		return GB_STORE_ERROR;
	}
	if (gb_hash_bytes(bytes, len, hash) != 0) {
		snprintf(s->err, sizeof s->err, "cannot hash the checkpoint");
		return GB_STORE_ERROR;
	}
	rc = gb_store_begin(s);
	if (rc != GB_STORE_OK)
		return rc;
	rc = gb_store_prep(s, "INSERT OR REPLACE INTO checkpoints (job, hash, state, saved_at) "
			   "VALUES (?1, ?2, ?3, ?4)", &st);
	if (rc == GB_STORE_OK) {
		sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
		sqlite3_bind_text(st, 2, hash, -1, SQLITE_STATIC);
		sqlite3_bind_blob(st, 3, len ? bytes : "", (int)len, SQLITE_STATIC);
		sqlite3_bind_text(st, 4, gb_clock_rfc3339(now), -1, SQLITE_STATIC);
		rc = gb_store_step_write(s, st);
	}
	sqlite3_finalize(st);
	return gb_store_end(s, rc);
}

int gb_store_ckpt_get(gb_store *s, const char *id, void **bytes, size_t *len)
{
	sqlite3_stmt *st = NULL;
	int rc = gb_store_prep(s, "SELECT hash, state FROM checkpoints WHERE job=?1", &st);
	int step;

	*bytes = NULL;
	*len = 0;
	if (rc != GB_STORE_OK)
		return rc;
	sqlite3_bind_text(st, 1, id, -1, SQLITE_STATIC);
	step = sqlite3_step(st);
	if (step == SQLITE_ROW) {
		const char *hash = (const char *)sqlite3_column_text(st, 0);
		const void *b = sqlite3_column_blob(st, 1);
		size_t n = (size_t)sqlite3_column_bytes(st, 1);
		char h[GB_ID_LEN + 1];

		rc = GB_STORE_NONE;      /* a row whose bytes do not hash to its hash: none */
		if (hash != NULL && gb_hash_bytes(b, n, h) == 0 && strcmp(h, hash) == 0) {
			*bytes = malloc(n > 0 ? n : 1);
			if (*bytes == NULL) {
				snprintf(s->err, sizeof s->err, "out of memory for a checkpoint");
				rc = GB_STORE_ERROR;
			} else {
				if (n > 0)
					memcpy(*bytes, b, n);
				*len = n;
				rc = GB_STORE_OK;
			}
		}
	} else if (step == SQLITE_DONE) {
		rc = GB_STORE_NONE;
	} else {
		rc = gb_store_fail(s, "read the checkpoint");
	}
	sqlite3_finalize(st);
	return rc;
}

int gb_store_ckpt_clear(gb_store *s, const char *id)
{
	return gb_store_delete_job(s, "DELETE FROM checkpoints WHERE job=?1", id);
}
