/*
 * test_checkpoint.c: the checkpoints of single-task jobs through the task sink (api.h,
 * gb_task_sink; their byte forms in api/checkpoint.c). For a simulate job (error-targeted:
 * taylor, companion, check; a spectrum; 30 T) and an ihb continuation on the shooting
 * equations, run once with a sink that keeps every checkpoint (every 0 s: at each
 * section time or step):
 *   - the result text is the same as without a sink (saving changes nothing);
 *   - a task given its first, middle or last checkpoint as resume gives the result text
 *     of the uninterrupted run but for the cost block's times, and its note says it
 *     resumed;
 *   - bytes cut short, with a flipped header byte, or of the other kind are refused with
 *     a note, and the task runs from the start to the same text.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api/api.h"
#include "tests/test.h"

#define KEPT_MAX 4096

typedef struct keep {
	unsigned char *bytes[KEPT_MAX];
	size_t len[KEPT_MAX];
	int n;                    /* checkpoints kept */
	char note[512];           /* the last note */
} keep;

static void on_checkpoint(const void *bytes, size_t len, void *ctx)
{
	keep *k = ctx;

	if (k->n == KEPT_MAX)
		return;
	k->bytes[k->n] = malloc(len);
	memcpy(k->bytes[k->n], bytes, len);
	k->len[k->n++] = len;
}

static void on_note(const char *text, void *ctx)
{
	snprintf(((keep *)ctx)->note, sizeof ((keep *)ctx)->note, "%s", text);
}

/* The text with every "..._s": number (the cost block's times) set to 0 (in place). */
static void no_times(char *s)
{
	char *p = s, *q = s;

	while (*p != '\0') {
		if (p[0] == '_' && p[1] == 's' && p[2] == '"' && p[3] == ':') {
			memcpy(q, "_s\":0", 5);
			q += 5;
			p += 4;
			while (*p != ',' && *p != '}' && *p != '\0')
				p++;
			continue;
		}
		*q++ = *p++;
	}
	*q = '\0';
}

/* Run the job's one task with a sink (k NULL: none; resume: bytes to go on from) and
 * reduce: the result text (malloc'd) or NULL. */
static char *run(const gb_job *job, keep *k, const void *resume, size_t resume_len)
{
	gb_task_sink sink = { .ctx = k, .checkpoint = on_checkpoint, .checkpoint_every_s = 1e-9,
			      .resume = resume, .resume_len = resume_len, .note = on_note };
	gb_task_result *res = NULL;
	gb_problem p;
	char *text = NULL;
	size_t len;

	if (gb_job_run_task_sink(job, 0, NULL, NULL, k != NULL ? &sink : NULL, &res, &p) != GB_OK)
		return NULL;
	if (gb_job_reduce(job, &res, &text, &len, &p) != GB_OK)
		text = NULL;
	gb_task_result_free(res);
	return text;
}

static void check_job(const char *what, const char *spec, const keep *other)
{
	static keep k, r;
	gb_problem p;
	gb_job *job = gb_job_parse(spec, strlen(spec), &p);
	char *plain, *kept, *bad;
	int pick[3], j, i;

	GB_CHECK(job != NULL, "%s: parses (%s)", what, job ? "" : p.detail);
	if (job == NULL)
		return;
	memset(&k, 0, sizeof k);
	plain = run(job, NULL, NULL, 0);
	kept = run(job, &k, NULL, 0);
	GB_CHECK(plain != NULL && kept != NULL, "%s: runs", what);
	if (plain == NULL || kept == NULL)
		goto out;
	no_times(plain);
	no_times(kept);
	GB_CHECK(strcmp(plain, kept) == 0, "%s: keeping checkpoints changes nothing", what);
	printf("%s: %d checkpoints, the last %zu bytes\n", what, k.n, k.n ? k.len[k.n - 1] : 0);
	GB_CHECK(k.n >= 3, "%s: %d checkpoints", what, k.n);
	if (k.n < 3)
		goto out;
	pick[0] = 0;
	pick[1] = k.n / 2;
	pick[2] = k.n - 1;
	for (j = 0; j < 3; j++) {
		char *t;

		memset(&r, 0, sizeof r);
		t = run(job, &r, k.bytes[pick[j]], k.len[pick[j]]);
		GB_CHECK(t != NULL, "%s: resumed from checkpoint %d", what, pick[j]);
		if (t == NULL)
			continue;
		no_times(t);
		GB_CHECK(strcmp(t, plain) == 0, "%s: resumed from checkpoint %d of %d: the same "
			 "text", what, pick[j], k.n);
		GB_CHECK(strncmp(r.note, "resumed from a checkpoint", 25) == 0, "%s: noted (%s)",
			 what, r.note);
		free(t);
		for (i = 0; i < r.n; i++)
			free(r.bytes[i]);
	}
	/* bytes that are not this job's state */
	for (j = 0; j < 3; j++) {
		unsigned char *b = malloc(k.len[pick[1]]);
		size_t n = k.len[pick[1]];

		memcpy(b, k.bytes[pick[1]], n);
		if (j == 0)
			n -= 9;              /* cut short */
		else if (j == 1)
			b[0] ^= 0x40;        /* the magic */
		memset(&r, 0, sizeof r);
		bad = j == 2 ? run(job, &r, other->bytes[0], other->len[0]) : run(job, &r, b, n);
		GB_CHECK(bad != NULL, "%s: foreign bytes %d: runs", what, j);
		if (bad != NULL) {
			no_times(bad);
			GB_CHECK(strcmp(bad, plain) == 0, "%s: foreign bytes %d: from the start, "
				 "the same text", what, j);
			GB_CHECK(strstr(r.note, "runs from the start") != NULL, "%s: foreign bytes "
				 "%d noted (%s)", what, j, r.note);
		}
		free(bad);
		free(b);
		for (i = 0; i < r.n; i++)
			free(r.bytes[i]);
	}
out:
	free(plain);
	free(kept);
	gb_job_free(job);
	for (i = 0; i < k.n; i++)
		free(k.bytes[i]);
}

/* The checkpoints of spec's task into k. */
static void collect(const char *spec, keep *k)
{
	gb_problem p;
	gb_job *job = gb_job_parse(spec, strlen(spec), &p);

	GB_CHECK(job != NULL, "parses (%s)", job ? "" : p.detail);
	if (job != NULL)
		free(run(job, k, NULL, 0));
	gb_job_free(job);
	GB_CHECK(k->n > 0, "checkpoints kept (%d)", k->n);
}

int main(void)
{
	static keep simk, contk;
	static const char *sim = "{\"kind\":\"simulate\",\"model\":{\"gamma\":2.7},"
		"\"t_end\":{\"periods\":30},\"transient\":{\"periods\":2},"
		"\"integrator\":{\"error\":1e-8},\"output\":{\"max_points\":300,"
		"\"spectrum\":{\"samples\":1024,\"segments\":2}}}";
	static const char *cont = "{\"kind\":\"ihb\",\"method\":\"shooting\",\"model\":"
		"{\"gamma\":2.95},\"initial\":[-2,-3,-3],\"max_points\":4,\"integrator\":"
		"{\"method\":\"dop853\",\"rtol\":1e-8},\"continuation\":{\"parameter\":\"gamma\","
		"\"from\":2.86,\"to\":3.08,\"max_points\":20,\"max_period\":1}}";
	int i;

	collect(sim, &simk);
	collect(cont, &contk);
	if (simk.n > 0 && contk.n > 0) {
		check_job("simulate", sim, &contk);      /* the other kind's bytes: refused */
		check_job("continuation", cont, &simk);
	}
	for (i = 0; i < simk.n; i++)
		free(simk.bytes[i]);
	for (i = 0; i < contk.n; i++)
		free(contk.bytes[i]);
	return gb_test_done();
}
