/*
 * runcmd.c: `gimbal run SPEC.json|- [--db PATH] [--no-cache]`: one job without a daemon.
 *
 * The spec goes through the same api functions as POST /v1/jobs, so the id and the
 * result bytes are the daemon's. With a store (the default, the same file serve uses),
 * a done job is answered from it and a computed one is stored as done, so that a daemon
 * on that file later serves it as a cache hit; the store's WAL, busy timeout and
 * IMMEDIATE writes make this safe beside a running daemon. stdout gets exactly the
 * result bytes; problems go to stderr as JSON.
 */
#include "server/cmd.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api/api.h"
#include "server/buf.h"
#include "server/config.h"
#include "server/hash.h"
#include "server/store.h"

#define GB_RUN_MAX_SPEC (64u << 20)  /* bytes of spec read at most */

static const char gb_run_usage[] =
	"usage: gimbal run SPEC.json|- [--db PATH] [--no-cache]\n"
	"  Run one job spec without a daemon and print its result JSON on stdout.\n"
	"  --db PATH    store to answer from and to write to (GIMBAL_DB, ./gimbal.db)\n"
	"  --no-cache   compute and print without touching any store\n";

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
	int no_cache = 0, rc = 2, a;
	gb_store *store = NULL;
	gb_job *job = NULL;
	gb_problem p;
	gb_state st;
	size_t len;
	gb_buf text;

	gb_buf_init(&text, GB_RUN_MAX_SPEC);
	memset(&p, 0, sizeof p);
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
	job = gb_job_parse(text.data ? text.data : "", text.len, &p);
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
	if (gb_job_run(job, NULL, NULL, &result, &len, &p) != GB_OK) {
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
