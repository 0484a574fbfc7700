/*
 * test_store.c: results through the store (server/store.h), which moves them by
 * incremental blob I/O (zeroblob, then sqlite3_blob_write; length(result), then
 * sqlite3_blob_read). Reference: the bytes given, exactly (length and content, NUL
 * bytes included), on both ways a result is written (the daemon's finish of a running
 * job, and put_done of `gimbal run`), for sizes 0, 1, a page, an overflow chain and
 * 12 MB; the rows' state rules (finish of a row not running writes nothing, put_done of
 * a done row keeps the stored bytes); and the result of a job not done is no bytes.
 * The task records of `gimbal run --mpi` (gb_store_task_*): the bytes and hash given
 * come back per task in task order (a task written twice keeps its last bytes), counted
 * per job, another job's rows apart, and cleared per job.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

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
	}
	gb_store_free(s);
	unlink(db);
	snprintf(side, sizeof side, "%s-wal", db);
	unlink(side);
	snprintf(side, sizeof side, "%s-shm", db);
	unlink(side);
	return gb_test_done();
}
