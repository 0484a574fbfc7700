/*
 * test_store.c: results through the store (server/store.h), which moves them by
 * incremental blob I/O (zeroblob, then sqlite3_blob_write; length(result), then
 * sqlite3_blob_read). Reference: the bytes given, exactly (length and content, NUL
 * bytes included), on both ways a result is written (the daemon's finish of a running
 * job, and put_done of `gimbal run`), for sizes 0, 1, a page, an overflow chain and
 * 12 MB; the rows' state rules (finish of a row not running writes nothing, put_done of
 * a done row keeps the stored bytes); and the result of a job not done is no bytes.
 *
 * I/O faults (test_faults): a shim VFS over SQLite's default one fails the k-th write,
 * either from then on (a disk that fills up: SQLITE_FULL) or that write alone (a
 * transient SQLITE_IOERR), for every k of a fault-free run of a scripted job life. Each
 * call either succeeds or returns GB_STORE_ERROR (full ones flagged by gb_store_full);
 * afterwards, on a fresh connection without faults, the file passes integrity_check,
 * every call that succeeded is there with its exact bytes, no call that failed left a
 * trace, and the store takes the same script again.
 * The task records of `gimbal run --mpi` (gb_store_task_*): the bytes and hash given
 * come back per task in task order (a task written twice keeps its last bytes), counted
 * per job, another job's rows apart, and cleared per job. gb_store_put_failed writes a
 * new or failed row failed (error, progress) and leaves queued, running and done rows.
 *
 * Owned rows (test_owned, store.h): a row this process owns is running with its name and
 * a heartbeat, which the daemon's calls leave (recover, submit, claim, finish, requeue,
 * cancel: nothing changes) and another owner cannot take; its heartbeat and failure are
 * its own (another owner's: NONE); put_done and put_failed end it and clear the owner.
 * Lost owners, each turned failed by a reader once with a problem naming the owner and
 * why: a child process that exited (waited for: ESRCH; not waited for: a zombie), this
 * process's pid with another start time (a reused pid), an owner on another host whose
 * heartbeat is old (written back to 2020); the same on another host with a fresh
 * heartbeat stays running. Then submit requeues the failed row. A store file of the old
 * schema (no interrupts or owner columns) opens with its rows as they were, gains the
 * columns (twice opened: added once), and takes an owner.
 */
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include <sqlite3.h>

#include "server/store.h"
#include "tests/test.h"

/* n deterministic bytes (xorshift), NUL bytes among them. */
static char *gb_bytes(size_t n, uint64_t seed)
{
	char *b = malloc(n + 1);
	size_t i;

	for (i = 0; b != NULL && i < n; i++) {
		seed ^= seed << 13;
		seed ^= seed >> 7;
		seed ^= seed << 17;
		b[i] = (char)(seed >> 24);
	}
	return b;
}

/* A 64-hex-digit id from k. */
static void gb_id(char id[GB_ID_LEN + 1], int k)
{
	snprintf(id, GB_ID_LEN + 1, "%064x", k);
}

/* The stored result of id equals want (n bytes) and is NUL-terminated. */
static void gb_check_result(gb_store *s, const char *id, const char *want, size_t n,
			    const char *what)
{
	gb_state st = GB_STATE_QUEUED;
	char *blob = NULL;
	size_t len = 1;
	int rc = gb_store_result(s, id, &st, &blob, &len);

	GB_CHECK(rc == GB_STORE_OK && st == GB_STATE_DONE, "%s: read back (%d: %s)", what,
		 rc, gb_store_errmsg(s));
	GB_CHECK(blob != NULL && len == n && (n == 0 || memcmp(blob, want, n) == 0) &&
		 blob[n] == '\0', "%s: the %zu bytes back exactly (got %zu)", what, n, len);
	free(blob);
}

static void test_sizes(gb_store *s)
{
	static const size_t sizes[] = {0, 1, 4096, 100000, 12u << 20};
	char id[GB_ID_LEN + 1], what[64], *spec = NULL, *b;
	gb_submit how;
	int attempts, k;

	for (k = 0; k < 5; k++) {
		b = gb_bytes(sizes[k], 0x1234567u + (uint64_t)k);
		GB_CHECK(b != NULL, "memory");
		if (b == NULL)
			return;
		/* The daemon's way: queued, claimed, finished done. */
		gb_id(id, 100 + k);
		snprintf(what, sizeof what, "finish of %zu bytes", sizes[k]);
		GB_CHECK(gb_store_submit(s, id, "simulate", "{}", 2, &how) == GB_STORE_OK &&
			 gb_store_claim(s, id, &spec, &attempts) == GB_STORE_OK,
			 "%s: submitted and claimed", what);
		free(spec);
		spec = NULL;
		GB_CHECK(gb_store_finish(s, id, GB_STATE_DONE, b, sizes[k], NULL, 1) ==
			 GB_STORE_OK, "%s: stored (%s)", what, gb_store_errmsg(s));
		gb_check_result(s, id, b, sizes[k], what);
		/* A second finish finds the row done, not running: nothing changes. */
		GB_CHECK(gb_store_finish(s, id, GB_STATE_DONE, "x", 1, NULL, 1) == GB_STORE_NONE,
			 "%s: finish of a done row does nothing", what);
		gb_check_result(s, id, b, sizes[k], what);
		/* gimbal run's way: put_done of a new row, then of the done row (kept). */
		gb_id(id, 200 + k);
		snprintf(what, sizeof what, "put_done of %zu bytes", sizes[k]);
		GB_CHECK(gb_store_put_done(s, id, "simulate", "{}", 2, "2026-01-01T00:00:00Z",
					   b, sizes[k]) == GB_STORE_OK, "%s: stored (%s)", what,
			 gb_store_errmsg(s));
		gb_check_result(s, id, b, sizes[k], what);
		GB_CHECK(gb_store_put_done(s, id, "simulate", "{}", 2, "2026-01-01T00:00:00Z",
					   "other", 5) == GB_STORE_OK, "%s: again", what);
		gb_check_result(s, id, b, sizes[k], what);
		free(b);
	}
}

static void test_not_done(gb_store *s)
{
	char id[GB_ID_LEN + 1], *blob = (char *)"sentinel";
	gb_state st = GB_STATE_DONE;
	size_t len = 7;
	gb_submit how;

	gb_id(id, 300);
	GB_CHECK(gb_store_submit(s, id, "simulate", "{}", 2, &how) == GB_STORE_OK, "submitted");
	GB_CHECK(gb_store_result(s, id, &st, &blob, &len) == GB_STORE_OK &&
		 st == GB_STATE_QUEUED && blob == NULL && len == 0, "queued: no bytes");
	gb_id(id, 301);
	GB_CHECK(gb_store_result(s, id, &st, &blob, &len) == GB_STORE_NONE && blob == NULL,
		 "unknown id: NONE");
}

/* put_failed (`gimbal run --mpi`): a new row failed with its error and progress; a
 * failed row again; never over a queued, running or done row; put_done then ends it
 * done. */
static void test_put_failed(gb_store *s)
{
	const char *t0 = "2026-01-01T00:00:00Z";
	char id[GB_ID_LEN + 1], *spec = NULL;
	gb_submit how;
	gb_row row;
	int att;

	memset(&row, 0, sizeof row);
	gb_id(id, 400);
	GB_CHECK(gb_store_put_failed(s, id, "basin", "{}", 2, t0, "{\"a\":1}", 0.4, NULL) ==
		 GB_STORE_OK, "put_failed of a new row (%s)", gb_store_errmsg(s));
	GB_CHECK(gb_store_get(s, id, 0, &row) == GB_STORE_OK && row.state == GB_STATE_FAILED &&
		 row.error != NULL && strcmp(row.error, "{\"a\":1}") == 0 &&
		 row.progress == 0.4 && row.attempts == 1, "a failed row with its error");
	gb_row_clear(&row);
	GB_CHECK(gb_store_put_failed(s, id, "basin", "{}", 2, t0, "{\"a\":2}", 0.6, NULL) ==
		 GB_STORE_OK && gb_store_get(s, id, 0, &row) == GB_STORE_OK &&
		 strcmp(row.error, "{\"a\":2}") == 0 && row.progress == 0.6 &&
		 row.attempts == 2, "put_failed of a failed row: the new error");
	gb_row_clear(&row);
	GB_CHECK(gb_store_put_done(s, id, "basin", "{}", 2, t0, "r", 1) == GB_STORE_OK &&
		 gb_store_get(s, id, 0, &row) == GB_STORE_OK && row.state == GB_STATE_DONE &&
		 row.error == NULL, "put_done of the failed row: done");
	gb_row_clear(&row);
	GB_CHECK(gb_store_put_failed(s, id, "basin", "{}", 2, t0, "{}", 0, NULL) == GB_STORE_NONE &&
		 gb_store_get(s, id, 0, &row) == GB_STORE_OK && row.state == GB_STATE_DONE,
		 "put_failed leaves a done row");
	gb_row_clear(&row);
	gb_id(id, 401);
	GB_CHECK(gb_store_submit(s, id, "basin", "{}", 2, &how) == GB_STORE_OK, "submitted");
	GB_CHECK(gb_store_put_failed(s, id, "basin", "{}", 2, t0, "{}", 0, NULL) == GB_STORE_NONE,
		 "put_failed leaves a queued row");
	GB_CHECK(gb_store_claim(s, id, &spec, &att) == GB_STORE_OK, "claimed");
	free(spec);
	GB_CHECK(gb_store_put_failed(s, id, "basin", "{}", 2, t0, "{}", 0, NULL) == GB_STORE_NONE &&
		 gb_store_get(s, id, 0, &row) == GB_STORE_OK && row.state == GB_STATE_RUNNING,
		 "put_failed leaves a running row to its daemon");
	gb_row_clear(&row);
}

/* ---- owned rows ------------------------------------------------------------------ */

/* The row of id read by a reader (get) is `want`; with a lost owner, its error names the
 * owner and says why (why), owner and heartbeat cleared. */
static void gb_check_owned(gb_store *s, const char *id, gb_state want, const char *owner,
			   const char *why, const char *what)
{
	gb_row row;
	int rc = gb_store_get(s, id, 0, &row);

	GB_CHECK(rc == GB_STORE_OK && row.state == want, "%s: %s (got %s, %d: %s)", what,
		 gb_state_str(want), rc == GB_STORE_OK ? gb_state_str(row.state) : "no row", rc,
		 gb_store_errmsg(s));
	if (rc != GB_STORE_OK)
		return;
	if (want == GB_STATE_RUNNING) {
		GB_CHECK(strcmp(row.owner, owner) == 0 && row.heartbeat_at[0] != '\0',
			 "%s: owned by '%s' with a heartbeat (got '%s')", what, owner, row.owner);
	} else {
		GB_CHECK(row.owner[0] == '\0' && row.heartbeat_at[0] == '\0', "%s: the owner "
			 "cleared (got '%s')", what, row.owner);
	}
	if (why != NULL)
		GB_CHECK(row.error != NULL && strstr(row.error, owner) != NULL &&
			 strstr(row.error, why) != NULL &&
			 strstr(row.error, "problems/job-failed") != NULL &&
			 strstr(row.error, "\"instance\":\"/v1/jobs/") != NULL,
			 "%s: the problem names '%s' and says '%s' (got %s)", what, owner, why,
			 row.error ? row.error : "no error");
	gb_row_clear(&row);
}

/* An owner that is not this process: pid on host, start, named as gb_owner_self would. */
static void gb_fake_owner(gb_owner *o, const char *host, long pid, long long start)
{
	memset(o, 0, sizeof *o);
	snprintf(o->host, sizeof o->host, "%s", host);
	o->pid = pid;
	o->start = start;
	snprintf(o->name, sizeof o->name, "mpi pid %ld on %s", pid, host);
}

/* A child that exited: reaped (its pid then names no process), or left a zombie. */
static long gb_dead_child(int reap)
{
	pid_t pid = fork();

	if (pid == 0)
		_exit(0);
	if (pid > 0 && reap)
		waitpid(pid, NULL, 0);
	else if (pid > 0)
		while (1) {   /* exited, not reaped: waitid with WNOWAIT sees it */
			siginfo_t si;

			memset(&si, 0, sizeof si);
			if (waitid(P_PID, (id_t)pid, &si, WEXITED | WNOWAIT) == 0)
				break;
		}
	return (long)pid;
}

static void test_owned(gb_store *s, const char *db)
{
	const char *t0 = "2026-01-01T00:00:00.000Z";
	char id[GB_ID_LEN + 1], *spec = NULL, name[160];
	gb_owner me, other, lost;
	gb_submit how;
	gb_row holder;
	long zombie;
	int att, rq = -1, fl = -1;
	sqlite3 *raw = NULL;

	GB_CHECK(gb_owner_self(&me, "mpi") == 0 && me.pid == (long)getpid() && me.start >= 0,
		 "this process as an owner (start %lld)", me.start);
	snprintf(name, sizeof name, "mpi pid %ld on %s", (long)getpid(), me.host);
	GB_CHECK(strcmp(me.name, name) == 0, "the owner's name '%s'", me.name);
	/* a live owner: the daemon's calls leave its row */
	gb_id(id, 500);
	GB_CHECK(gb_store_own(s, id, "basin", "{}", 2, t0, &me, NULL) == GB_STORE_OK,
		 "own a new row (%s)", gb_store_errmsg(s));
	gb_check_owned(s, id, GB_STATE_RUNNING, me.name, NULL, "owned");
	GB_CHECK(gb_store_recover(s, 3, 3, NULL, 0, &rq, &fl) == GB_STORE_OK && fl == 0,
		 "recover fails nothing (requeued %d: the daemon's, failed %d)", rq, fl);
	GB_CHECK(gb_store_submit(s, id, "basin", "{}", 2, &how) == GB_STORE_OK &&
		 how == GB_SUBMIT_EXISTING, "submit of the owned row: existing");
	GB_CHECK(gb_store_claim(s, id, &spec, &att) == GB_STORE_NONE &&
		 gb_store_finish(s, id, GB_STATE_DONE, "x", 1, NULL, 1) == GB_STORE_NONE &&
		 gb_store_requeue(s, id) == GB_STORE_NONE &&
		 gb_store_cancel(s, id, GB_STATE_RUNNING, "{}") == GB_STORE_NONE,
		 "claim, finish, requeue and cancel leave the owned row");
	free(spec);
	gb_check_owned(s, id, GB_STATE_RUNNING, me.name, NULL, "owned, after the daemon's calls");
	other = me;
	snprintf(other.name, sizeof other.name, "mpi pid %ld on %s (2)", me.pid, me.host);
	GB_CHECK(gb_store_own(s, id, "basin", "{}", 2, t0, &other, &holder) == GB_STORE_NONE &&
		 holder.state == GB_STATE_RUNNING && strcmp(holder.owner, me.name) == 0,
		 "another owner cannot take it: the holder named ('%s')", holder.owner);
	gb_row_clear(&holder);
	GB_CHECK(gb_store_heartbeat(s, id, &me, 0.25) == GB_STORE_OK &&
		 gb_store_heartbeat(s, id, &other, 0.5) == GB_STORE_NONE,
		 "the heartbeat is the owner's alone");
	GB_CHECK(gb_store_put_failed(s, id, "basin", "{}", 2, t0, "{\"b\":1}", 0, NULL) ==
		 GB_STORE_NONE && gb_store_put_failed(s, id, "basin", "{}", 2, t0, "{\"b\":1}",
						      0, &other) == GB_STORE_NONE,
		 "put_failed without the owner leaves the owned row");
	{
		gb_row row;

		GB_CHECK(gb_store_get(s, id, 0, &row) == GB_STORE_OK && row.progress == 0.25,
			 "the heartbeat's progress (got %g)", row.progress);
		gb_row_clear(&row);
	}
	GB_CHECK(gb_store_put_failed(s, id, "basin", "{}", 2, t0, "{\"b\":2}", 0.5, &me) ==
		 GB_STORE_OK, "put_failed of the owner");
	gb_check_owned(s, id, GB_STATE_FAILED, me.name, NULL, "the owner's failure");
	GB_CHECK(gb_store_own(s, id, "basin", "{}", 2, t0, &me, NULL) == GB_STORE_OK,
		 "own the failed row again");
	GB_CHECK(gb_store_put_done(s, id, "basin", "{}", 2, t0, "r", 1) == GB_STORE_OK,
		 "put_done of the owned row");
	gb_check_owned(s, id, GB_STATE_DONE, me.name, NULL, "the owner's result");
	GB_CHECK(gb_store_own(s, id, "basin", "{}", 2, t0, &me, &holder) == GB_STORE_NONE &&
		 holder.state == GB_STATE_DONE, "a done row is not taken");
	gb_row_clear(&holder);

	/* lost owners: this host's pid gone, a zombie, a reused pid */
	gb_fake_owner(&lost, me.host, gb_dead_child(1), -1);
	gb_id(id, 501);
	GB_CHECK(gb_store_own(s, id, "basin", "{}", 2, t0, &lost, NULL) == GB_STORE_OK &&
		 gb_store_task_put(s, id, 0, "h", "x", 1) == GB_STORE_OK, "owned by a dead pid");
	gb_check_owned(s, id, GB_STATE_FAILED, lost.name, "was lost: its process is gone. The "
		       "store holds 1 finished task of it", "a dead pid");
	GB_CHECK(gb_store_submit(s, id, "basin", "{}", 2, &how) == GB_STORE_OK &&
		 how == GB_SUBMIT_REQUEUED, "submit requeues the lost owner's row");
	zombie = gb_dead_child(0);
	gb_fake_owner(&lost, me.host, zombie, -1);
	gb_id(id, 502);
	GB_CHECK(gb_store_own(s, id, "basin", "{}", 2, t0, &lost, NULL) == GB_STORE_OK,
		 "owned by a zombie");
	gb_check_owned(s, id, GB_STATE_FAILED, lost.name, "(a zombie)", "a zombie");
	waitpid((pid_t)zombie, NULL, 0);
	gb_fake_owner(&lost, me.host, me.pid, me.start + 1);
	gb_id(id, 503);
	GB_CHECK(gb_store_own(s, id, "basin", "{}", 2, t0, &lost, NULL) == GB_STORE_OK,
		 "owned by this pid with another start time");
	gb_check_owned(s, id, GB_STATE_FAILED, lost.name, "is another process now",
		       "a reused pid");
	/* another host: the heartbeat decides */
	gb_fake_owner(&lost, "elsewhere.invalid", 4242, 17);
	gb_id(id, 504);
	GB_CHECK(gb_store_own(s, id, "basin", "{}", 2, t0, &lost, NULL) == GB_STORE_OK,
		 "owned on another host");
	GB_CHECK(gb_store_recover(s, 3, 3, NULL, 0, &rq, &fl) == GB_STORE_OK && rq == 0 &&
		 fl == 0, "recover leaves another host's fresh owner (%d, %d)", rq, fl);
	gb_check_owned(s, id, GB_STATE_RUNNING, lost.name, NULL, "a fresh heartbeat");
	GB_CHECK(sqlite3_open(db, &raw) == SQLITE_OK &&
		 sqlite3_exec(raw, "UPDATE jobs SET heartbeat_at='2020-01-01T00:00:00.000Z' "
			      "WHERE owner_host='elsewhere.invalid'", NULL, NULL, NULL) ==
		 SQLITE_OK, "the heartbeat back to 2020");
	sqlite3_close(raw);
	{
		long long counts[GB_STATE_COUNT];

		GB_CHECK(gb_store_count(s, counts) == GB_STORE_OK && counts[GB_STATE_RUNNING] == 0,
			 "count reads the stale row failed (running %lld)",
			 counts[GB_STATE_RUNNING]);
	}
	gb_check_owned(s, id, GB_STATE_FAILED, lost.name, "its last heartbeat "
		       "(2020-01-01T00:00:00.000Z) is ", "an old heartbeat");
}

/* An old store (no interrupts, no owner columns) opens and gains them, rows kept. */
static void test_migration(const char *db)
{
	static const char old[] =
		"CREATE TABLE jobs (seq INTEGER PRIMARY KEY AUTOINCREMENT, id TEXT NOT NULL "
		"UNIQUE, kind TEXT NOT NULL, spec TEXT NOT NULL, status TEXT NOT NULL CHECK "
		"(status IN ('queued','running','done','failed','cancelled')), progress REAL "
		"NOT NULL DEFAULT 0, created_at TEXT NOT NULL, started_at TEXT, finished_at "
		"TEXT, attempts INTEGER NOT NULL DEFAULT 0, error TEXT, result BLOB);"
		"INSERT INTO jobs (id, kind, spec, status, progress, created_at, result) VALUES "
		"('0000000000000000000000000000000000000000000000000000000000000001', 'basin', "
		"'{}', 'done', 1, '2025-01-01T00:00:00.000Z', 'abc'),"
		"('0000000000000000000000000000000000000000000000000000000000000002', 'basin', "
		"'{}', 'running', 0.5, '2025-01-01T00:00:00.000Z', NULL);";
	char err[256], id[GB_ID_LEN + 1], *blob = NULL;
	sqlite3 *raw = NULL;
	sqlite3_stmt *st = NULL;
	gb_store *s, *t;
	gb_owner me;
	gb_state state;
	size_t len = 0;
	int cols = 0, rq = -1, fl = -1;

	GB_CHECK(sqlite3_open(db, &raw) == SQLITE_OK &&
		 sqlite3_exec(raw, old, NULL, NULL, NULL) == SQLITE_OK, "an old store file");
	sqlite3_close(raw);
	s = gb_store_new(db, err, sizeof err);
	t = s ? gb_store_new(db, err, sizeof err) : NULL;
	GB_CHECK(s != NULL && t != NULL, "the old file opens, twice (%s)", err);
	if (s == NULL || t == NULL) {
		gb_store_free(s);
		return;
	}
	gb_id(id, 1);
	GB_CHECK(gb_store_result(s, id, &state, &blob, &len) == GB_STORE_OK &&
		 state == GB_STATE_DONE && len == 3 && memcmp(blob, "abc", 3) == 0,
		 "its done row and result as they were");
	free(blob);
	gb_check_owned(t, id, GB_STATE_DONE, "", NULL, "an old done row, no owner");
	GB_CHECK(sqlite3_open(db, &raw) == SQLITE_OK &&
		 sqlite3_prepare_v2(raw, "SELECT count(*) FROM pragma_table_info('jobs') WHERE "
				    "name IN ('interrupts','owner','owner_host','owner_pid',"
				    "'owner_start','heartbeat_at')", -1, &st, NULL) == SQLITE_OK &&
		 sqlite3_step(st) == SQLITE_ROW && (cols = sqlite3_column_int(st, 0)) == 6,
		 "the six columns added (%d)", cols);
	sqlite3_finalize(st);
	sqlite3_close(raw);
	GB_CHECK(gb_store_recover(s, 3, 3, NULL, 0, &rq, &fl) == GB_STORE_OK && rq == 1 &&
		 fl == 0, "its running row (no owner: a daemon's) requeued (%d, %d)", rq, fl);
	gb_owner_self(&me, "mpi");
	gb_id(id, 3);
	GB_CHECK(gb_store_own(t, id, "basin", "{}", 2, "2026-01-01T00:00:00.000Z", &me, NULL) ==
		 GB_STORE_OK, "a migrated store takes an owner (%s)", gb_store_errmsg(t));
	gb_check_owned(s, id, GB_STATE_RUNNING, me.name, NULL, "owned in a migrated store");
	gb_store_free(t);
	gb_store_free(s);
}

/* ---- the fault-injecting VFS ---------------------------------------------------- */

static sqlite3_vfs *gb_base_vfs;
static long gb_writes;     /* writes seen since the fault was armed */
static long gb_fail_at;    /* the write that fails first (0: none) */
static int gb_fail_sticky; /* 1: every write from gb_fail_at on fails (a full disk) */

typedef struct gb_ffile {
	sqlite3_file base;     /* pMethods: the shim's */
	sqlite3_file *inner;   /* the default VFS's file, allocated just after */
} gb_ffile;

#define GB_INNER(f) (((gb_ffile *)(f))->inner)

static int gb_f_close(sqlite3_file *f)
{
	return GB_INNER(f)->pMethods->xClose(GB_INNER(f));
}
static int gb_f_read(sqlite3_file *f, void *b, int n, sqlite3_int64 o)
{
	return GB_INNER(f)->pMethods->xRead(GB_INNER(f), b, n, o);
}
static int gb_f_write(sqlite3_file *f, const void *b, int n, sqlite3_int64 o)
{
	if (gb_fail_at > 0) {
		gb_writes++;
		if (gb_writes == gb_fail_at || (gb_fail_sticky && gb_writes > gb_fail_at))
			return gb_fail_sticky ? SQLITE_FULL : SQLITE_IOERR_WRITE;
	}
	return GB_INNER(f)->pMethods->xWrite(GB_INNER(f), b, n, o);
}
static int gb_f_truncate(sqlite3_file *f, sqlite3_int64 size)
{
	return GB_INNER(f)->pMethods->xTruncate(GB_INNER(f), size);
}
/* No fsync: durability is test_restart's; this test is about consistency, and a few
 * thousand fsyncs would only cost time. */
static int gb_f_sync(sqlite3_file *f, int flags)
{
	(void)f;
	(void)flags;
	return SQLITE_OK;
}
static int gb_f_size(sqlite3_file *f, sqlite3_int64 *size)
{
	return GB_INNER(f)->pMethods->xFileSize(GB_INNER(f), size);
}
static int gb_f_lock(sqlite3_file *f, int l)
{
	return GB_INNER(f)->pMethods->xLock(GB_INNER(f), l);
}
static int gb_f_unlock(sqlite3_file *f, int l)
{
	return GB_INNER(f)->pMethods->xUnlock(GB_INNER(f), l);
}
static int gb_f_check(sqlite3_file *f, int *out)
{
	return GB_INNER(f)->pMethods->xCheckReservedLock(GB_INNER(f), out);
}
static int gb_f_fcntl(sqlite3_file *f, int op, void *arg)
{
	return GB_INNER(f)->pMethods->xFileControl(GB_INNER(f), op, arg);
}
static int gb_f_sector(sqlite3_file *f)
{
	return GB_INNER(f)->pMethods->xSectorSize(GB_INNER(f));
}
static int gb_f_dev(sqlite3_file *f)
{
	return GB_INNER(f)->pMethods->xDeviceCharacteristics(GB_INNER(f));
}
static int gb_f_shm_map(sqlite3_file *f, int i, int sz, int ext, void volatile **pp)
{
	return GB_INNER(f)->pMethods->xShmMap(GB_INNER(f), i, sz, ext, pp);
}
static int gb_f_shm_lock(sqlite3_file *f, int off, int n, int flags)
{
	return GB_INNER(f)->pMethods->xShmLock(GB_INNER(f), off, n, flags);
}
static void gb_f_shm_barrier(sqlite3_file *f)
{
	GB_INNER(f)->pMethods->xShmBarrier(GB_INNER(f));
}
static int gb_f_shm_unmap(sqlite3_file *f, int del)
{
	return GB_INNER(f)->pMethods->xShmUnmap(GB_INNER(f), del);
}

/* Version 2 methods (WAL's shared memory); no xFetch, so SQLite does not memory-map
 * writes past the shim. */
static const sqlite3_io_methods gb_f_methods = {
	2, gb_f_close, gb_f_read, gb_f_write, gb_f_truncate, gb_f_sync, gb_f_size,
	gb_f_lock, gb_f_unlock, gb_f_check, gb_f_fcntl, gb_f_sector, gb_f_dev,
	gb_f_shm_map, gb_f_shm_lock, gb_f_shm_barrier, gb_f_shm_unmap, NULL, NULL
};

static int gb_v_open(sqlite3_vfs *v, const char *name, sqlite3_file *f, int flags,
		     int *out)
{
	gb_ffile *ff = (gb_ffile *)f;
	int rc;

	(void)v;
	ff->inner = (sqlite3_file *)(ff + 1);
	ff->base.pMethods = NULL;
	rc = gb_base_vfs->xOpen(gb_base_vfs, name, ff->inner, flags, out);
	if (rc == SQLITE_OK && ff->inner->pMethods != NULL)
		ff->base.pMethods = &gb_f_methods;
	return rc;
}
static int gb_v_delete(sqlite3_vfs *v, const char *name, int sync)
{
	(void)v;
	return gb_base_vfs->xDelete(gb_base_vfs, name, sync);
}
static int gb_v_access(sqlite3_vfs *v, const char *name, int flags, int *out)
{
	(void)v;
	return gb_base_vfs->xAccess(gb_base_vfs, name, flags, out);
}
static int gb_v_full(sqlite3_vfs *v, const char *name, int n, char *out)
{
	(void)v;
	return gb_base_vfs->xFullPathname(gb_base_vfs, name, n, out);
}
static int gb_v_random(sqlite3_vfs *v, int n, char *out)
{
	(void)v;
	return gb_base_vfs->xRandomness(gb_base_vfs, n, out);
}
static int gb_v_sleep(sqlite3_vfs *v, int us)
{
	(void)v;
	return gb_base_vfs->xSleep(gb_base_vfs, us);
}
static int gb_v_time(sqlite3_vfs *v, double *t)
{
	(void)v;
	return gb_base_vfs->xCurrentTime(gb_base_vfs, t);
}
static int gb_v_err(sqlite3_vfs *v, int n, char *out)
{
	(void)v;
	return gb_base_vfs->xGetLastError(gb_base_vfs, n, out);
}

static sqlite3_vfs gb_fault_vfs = {
	1, 0, 1024, NULL, "gimbal-fault", NULL, gb_v_open, gb_v_delete, gb_v_access,
	gb_v_full, NULL, NULL, NULL, NULL, gb_v_random, gb_v_sleep, gb_v_time, gb_v_err,
	NULL, NULL, NULL, NULL
};

/* Install the shim as the default VFS (gb_store_new opens through the default). */
static int gb_fault_install(void)
{
	gb_base_vfs = sqlite3_vfs_find(NULL);
	if (gb_base_vfs == NULL)
		return -1;
	gb_fault_vfs.szOsFile = (int)sizeof(gb_ffile) + gb_base_vfs->szOsFile;
	gb_fault_vfs.mxPathname = gb_base_vfs->mxPathname;
	return sqlite3_vfs_register(&gb_fault_vfs, 1) == SQLITE_OK ? 0 : -1;
}

/* ---- the script and its check ---------------------------------------------------- */

enum { GB_OP_SUBMIT_A, GB_OP_CLAIM_A, GB_OP_FINISH_A, GB_OP_SUBMIT_B, GB_OP_CLAIM_B,
       GB_OP_FAIL_B, GB_OP_PUT_C, GB_OP_SUBMIT_D, GB_OP_CANCEL_D, GB_NOPS };

/* The job life: each call's return into ok[] (1 OK, 0 ERROR); a call whose row a
 * failed call did not make is still tried (it must then do nothing harmful). Counts
 * calls that returned an error other than NONE into *errors; *full those flagged full. */
static void gb_script(gb_store *s, const char *bigA, size_t nA, const char *bigC, size_t nC,
		      int ok[GB_NOPS], int *errors, int *full)
{
	char a[GB_ID_LEN + 1], b[GB_ID_LEN + 1], c[GB_ID_LEN + 1], d[GB_ID_LEN + 1];
	char *spec = NULL;
	int att, rc[GB_NOPS], i;
	gb_submit how;

	gb_id(a, 1);
	gb_id(b, 2);
	gb_id(c, 3);
	gb_id(d, 4);
	rc[GB_OP_SUBMIT_A] = gb_store_submit(s, a, "simulate", "{\"a\":1}", 7, &how);
	rc[GB_OP_CLAIM_A] = gb_store_claim(s, a, &spec, &att);
	free(spec);
	spec = NULL;
	rc[GB_OP_FINISH_A] = gb_store_finish(s, a, GB_STATE_DONE, bigA, nA, NULL, 1);
	rc[GB_OP_SUBMIT_B] = gb_store_submit(s, b, "basin", "{\"b\":2}", 7, &how);
	rc[GB_OP_CLAIM_B] = gb_store_claim(s, b, &spec, &att);
	free(spec);
	rc[GB_OP_FAIL_B] = gb_store_finish(s, b, GB_STATE_FAILED, NULL, 0,
					   "{\"status\":500}", 0.5);
	rc[GB_OP_PUT_C] = gb_store_put_done(s, c, "ihb", "{\"c\":3}", 7,
					    "2026-01-01T00:00:00Z", bigC, nC);
	rc[GB_OP_SUBMIT_D] = gb_store_submit(s, d, "simulate", "{\"d\":4}", 7, &how);
	rc[GB_OP_CANCEL_D] = gb_store_cancel(s, d, GB_STATE_QUEUED, "{\"status\":409}");
	for (i = 0; i < GB_NOPS; i++) {
		ok[i] = rc[i] == GB_STORE_OK;
		if (rc[i] == GB_STORE_ERROR) {
			(*errors)++;
			*full += gb_store_full(s);
		}
	}
}

/* The state row id must be in given what the calls that succeeded did. */
static gb_state gb_expect(const int ok[GB_NOPS], int submit, int claim, int end,
			  gb_state final, int *exists)
{
	*exists = ok[submit];
	if (!ok[submit])
		return GB_STATE_QUEUED;
	if (claim >= 0 && !ok[claim])
		return GB_STATE_QUEUED;
	if (!ok[end])
		return claim >= 0 ? GB_STATE_RUNNING : GB_STATE_QUEUED;
	return final;
}

static int gb_integrity_ok(const char *db)
{
	sqlite3 *h = NULL;
	sqlite3_stmt *st = NULL;
	int ok = 0;

	if (sqlite3_open_v2(db, &h, SQLITE_OPEN_READONLY, NULL) == SQLITE_OK &&
	    sqlite3_prepare_v2(h, "PRAGMA integrity_check", -1, &st, NULL) == SQLITE_OK &&
	    sqlite3_step(st) == SQLITE_ROW)
		ok = strcmp((const char *)sqlite3_column_text(st, 0), "ok") == 0 &&
		     sqlite3_step(st) == SQLITE_DONE;
	sqlite3_finalize(st);
	sqlite3_close(h);
	return ok;
}

static void gb_unlink_db(const char *db)
{
	char side[96];

	unlink(db);
	snprintf(side, sizeof side, "%s-wal", db);
	unlink(side);
	snprintf(side, sizeof side, "%s-shm", db);
	unlink(side);
}

/* One faulty run: fail write k (sticky or not) of the script on a fresh store. */
static void gb_fault_case(const char *db, long k, int sticky, const char *bigA, size_t nA,
			  const char *bigC, size_t nC, int *errors, int *full)
{
	static const int submit[4] = { GB_OP_SUBMIT_A, GB_OP_SUBMIT_B, GB_OP_PUT_C,
				       GB_OP_SUBMIT_D };
	static const int claim[4] = { GB_OP_CLAIM_A, GB_OP_CLAIM_B, -1, -1 };
	static const int end[4] = { GB_OP_FINISH_A, GB_OP_FAIL_B, GB_OP_PUT_C,
				    GB_OP_CANCEL_D };
	static const gb_state final[4] = { GB_STATE_DONE, GB_STATE_FAILED, GB_STATE_DONE,
					   GB_STATE_CANCELLED };
	char err[256], id[GB_ID_LEN + 1];
	int ok[GB_NOPS], j, e0 = *errors, ok2[GB_NOPS], e2 = 0, f2 = 0;
	gb_store *s;

	gb_unlink_db(db);
	gb_fail_at = 0;
	s = gb_store_new(db, err, sizeof err);
	GB_CHECK(s != NULL, "fault %ld: store opens (%s)", k, s ? "" : err);
	if (s == NULL)
		return;
	gb_writes = 0;
	gb_fail_at = k;
	gb_fail_sticky = sticky;
	gb_script(s, bigA, nA, bigC, nC, ok, errors, full);
	gb_fail_at = 0;
	gb_store_free(s);
	GB_CHECK(*errors > e0 || !sticky, "fault %ld (full): some call reports it", k);
	GB_CHECK(gb_integrity_ok(db), "fault %ld (%s): integrity_check ok", k,
		 sticky ? "full" : "transient");
	s = gb_store_new(db, err, sizeof err);
	GB_CHECK(s != NULL, "fault %ld: store reopens (%s)", k, s ? "" : err);
	if (s == NULL)
		return;
	for (j = 0; j < 4; j++) {
		gb_row row = { 0 };
		int exists, rc;
		gb_state want = gb_expect(ok, submit[j], claim[j], end[j], final[j], &exists);

		gb_id(id, j + 1);
		rc = gb_store_get(s, id, 0, &row);
		if (!exists) {
			GB_CHECK(rc == GB_STORE_NONE, "fault %ld: job %d, never submitted, "
				 "absent (rc %d)", k, j + 1, rc);
		} else {
			GB_CHECK(rc == GB_STORE_OK && row.state == want, "fault %ld (%s): job %d "
				 "%s, want %s", k, sticky ? "full" : "transient", j + 1,
				 rc == GB_STORE_OK ? gb_state_str(row.state) : "missing",
				 gb_state_str(want));
		}
		gb_row_clear(&row);
		if (exists && want == GB_STATE_DONE)
			gb_check_result(s, id, j == 0 ? bigA : bigC, j == 0 ? nA : nC,
					"after a fault");
	}
	/* The store takes the script again (rows it made are skipped or redone). */
	gb_store_free(s);
	gb_unlink_db(db);
	s = gb_store_new(db, err, sizeof err);
	if (s != NULL)
		gb_script(s, bigA, nA, bigC, nC, ok2, &e2, &f2);
	GB_CHECK(s != NULL && e2 == 0, "fault %ld: a fresh store runs the script", k);
	gb_store_free(s);
}

static void test_faults(const char *db)
{
	size_t nA = 100000, nC = 30000;
	char *bigA = gb_bytes(nA, 77), *bigC = gb_bytes(nC, 78);
	int ok[GB_NOPS], errors = 0, full = 0, sticky;
	long total, k, cases = 0;
	char err[256];
	gb_store *s;

	GB_CHECK(bigA != NULL && bigC != NULL && gb_fault_install() == 0, "shim installed");
	if (bigA == NULL || bigC == NULL)
		goto done;
	/* the fault-free run, to count its writes (the fault armed past the end) */
	gb_unlink_db(db);
	gb_fail_at = 0;
	s = gb_store_new(db, err, sizeof err);
	GB_CHECK(s != NULL, "store opens (%s)", s ? "" : err);
	if (s == NULL)
		goto done;
	gb_writes = 0;
	gb_fail_at = 1L << 40;
	gb_script(s, bigA, nA, bigC, nC, ok, &errors, &full);
	total = gb_writes;
	gb_fail_at = 0;
	gb_store_free(s);
	GB_CHECK(errors == 0 && total > 10, "fault-free script: %d errors, %ld writes", errors,
		 total);
	for (sticky = 1; sticky >= 0; sticky--) {
		int e = 0, f = 0;

		for (k = 1; k <= total; k++, cases++)
			gb_fault_case(db, k, sticky, bigA, nA, bigC, nC, &e, &f);
		if (sticky)
			GB_CHECK(f == e && e > 0, "a full disk: all %d failed calls flagged full "
				 "(%d)", e, f);
		printf("# %s faults at each of %ld writes: %d calls failed (%d flagged full), "
		       "store consistent after each\n", sticky ? "sticky SQLITE_FULL" :
		       "transient SQLITE_IOERR", total, e, f);
	}
done:
	gb_unlink_db(db);
	free(bigA);
	free(bigC);
}

typedef struct gb_seen {
	size_t n;
	size_t task[8];
	char hash[8][GB_ID_LEN + 1];
	size_t len[8];
	int same[8];
	const char *want[8];
} gb_seen;

static int gb_seen_one(size_t task, const char *hash, const void *bytes, size_t len,
		       void *ctx)
{
	gb_seen *v = ctx;

	if (v->n < 8) {
		v->task[v->n] = task;
		snprintf(v->hash[v->n], sizeof v->hash[v->n], "%s", hash);
		v->len[v->n] = len;
		v->same[v->n] = task < 8 && v->want[task] != NULL &&
				memcmp(bytes, v->want[task], len) == 0;
	}
	v->n++;
	return 0;
}

static void test_tasks(gb_store *s)
{
	char a[GB_ID_LEN + 1], b[GB_ID_LEN + 1], *x = gb_bytes(5000, 7), *y = gb_bytes(3, 9);
	gb_seen v;
	long long n = -1;

	memset(&v, 0, sizeof v);
	gb_id(a, 901);
	gb_id(b, 902);
	GB_CHECK(gb_store_task_put(s, a, 3, "h3", x, 5000) == GB_STORE_OK, "put 3");
	GB_CHECK(gb_store_task_put(s, a, 0, "h0", "old", 3) == GB_STORE_OK, "put 0");
	GB_CHECK(gb_store_task_put(s, a, 0, "h0b", y, 3) == GB_STORE_OK, "put 0 again");
	GB_CHECK(gb_store_task_put(s, b, 1, "hb", x, 10) == GB_STORE_OK, "put other job");
	GB_CHECK(gb_store_task_count(s, a, &n) == GB_STORE_OK && n == 2, "count %lld", n);
	v.want[0] = y;
	v.want[3] = x;
	GB_CHECK(gb_store_task_each(s, a, gb_seen_one, &v) == GB_STORE_OK, "each");
	GB_CHECK(v.n == 2 && v.task[0] == 0 && v.task[1] == 3, "tasks in order (%zu)", v.n);
	GB_CHECK(strcmp(v.hash[0], "h0b") == 0 && v.len[0] == 3 && v.same[0],
		 "task 0: its last bytes");
	GB_CHECK(strcmp(v.hash[1], "h3") == 0 && v.len[1] == 5000 && v.same[1],
		 "task 3: its bytes");
	GB_CHECK(gb_store_task_clear(s, a) == GB_STORE_OK, "clear");
	GB_CHECK(gb_store_task_count(s, a, &n) == GB_STORE_OK && n == 0, "cleared (%lld)", n);
	GB_CHECK(gb_store_task_count(s, b, &n) == GB_STORE_OK && n == 1, "other job kept");
	GB_CHECK(gb_store_task_clear(s, a) == GB_STORE_OK, "clear of nothing");
	free(x);
	free(y);
}

/* Checkpoint rows: put, replace, read back the last bytes, one row per job; a row whose
 * bytes no longer hash to its hash reads as none; clear. */
static void test_checkpoints(gb_store *s, const char *db)
{
	char a[GB_ID_LEN + 1], b[GB_ID_LEN + 1], *x = gb_bytes(70000, 3), *y = gb_bytes(11, 5);
	void *got = NULL;
	size_t len = 0;
	sqlite3 *raw = NULL;

	gb_id(a, 911);
	gb_id(b, 912);
	GB_CHECK(gb_store_ckpt_get(s, a, &got, &len) == GB_STORE_NONE && got == NULL,
		 "no checkpoint yet");
	GB_CHECK(gb_store_ckpt_put(s, a, x, 70000) == GB_STORE_OK, "put");
	GB_CHECK(gb_store_ckpt_put(s, a, y, 11) == GB_STORE_OK, "replace");
	GB_CHECK(gb_store_ckpt_put(s, b, x, 70000) == GB_STORE_OK, "put other job");
	GB_CHECK(gb_store_ckpt_get(s, a, &got, &len) == GB_STORE_OK && len == 11 &&
		 memcmp(got, y, 11) == 0, "the last bytes (%zu)", len);
	free(got);
	got = NULL;
	/* bytes changed behind the store's back: not offered */
	GB_CHECK(sqlite3_open(db, &raw) == SQLITE_OK &&
		 sqlite3_exec(raw, "UPDATE checkpoints SET state = x'00' WHERE job != ''", NULL,
			      NULL, NULL) == SQLITE_OK, "corrupt the rows");
	sqlite3_close(raw);
	GB_CHECK(gb_store_ckpt_get(s, b, &got, &len) == GB_STORE_NONE && got == NULL,
		 "a corrupt checkpoint reads as none");
	GB_CHECK(gb_store_ckpt_clear(s, a) == GB_STORE_OK && gb_store_ckpt_clear(s, a) ==
		 GB_STORE_OK, "clear, and clear of nothing");
	GB_CHECK(gb_store_ckpt_get(s, a, &got, &len) == GB_STORE_NONE, "cleared");
	free(x);
	free(y);
}

int main(void)
{
	char path[] = "/tmp/gimbal-test-store-XXXXXX", db[64], side[80], err[256];
	gb_store *s;
	int fd = mkstemp(path);

	if (fd < 0) {
		perror("mkstemp");
		return 1;
	}
	close(fd);
	unlink(path);
	snprintf(db, sizeof db, "%s.db", path);
	s = gb_store_new(db, err, sizeof err);
	GB_CHECK(s != NULL, "store opens (%s)", s ? "" : err);
	if (s != NULL) {
		test_sizes(s);
		test_not_done(s);
		test_tasks(s);
		test_checkpoints(s, db);
		test_put_failed(s);
		test_owned(s, db);
	}
	gb_store_free(s);
	snprintf(side, sizeof side, "%s-old.db", path);
	test_migration(side);
	gb_unlink_db(side);
	snprintf(side, sizeof side, "%s-f.db", path);
	test_faults(side);
	unlink(db);
	snprintf(side, sizeof side, "%s-wal", db);
	unlink(side);
	snprintf(side, sizeof side, "%s-shm", db);
	unlink(side);
	return gb_test_done();
}
