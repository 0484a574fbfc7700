/*
 * test_alloc_fail.c: allocation failure, injected. Every allocation of the project's own
 * code (malloc, calloc, realloc, linked with --wrap, so core/ and api/ are covered) and
 * every one of Jansson's (json_set_alloc_funcs) goes through a counter; for each small
 * job of every kind, the whole path the service takes (gb_job_parse, each task, the
 * reduce to the result's text) is run once to count its allocations, then again with the
 * k-th allocation failing, for every k (or an even sample of them on long runs). Each run
 * must end with the job's result, or with a problem that says out of memory (status 500 or
 * 503), never with a client error (the spec was fine), a wrong success or a crash; the
 * sanitizer build checks that nothing leaks on the failure paths.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "api/api.h"
#include "tests/test.h"

void *__real_malloc(size_t n);
void *__real_calloc(size_t n, size_t size);
void *__real_realloc(void *p, size_t n);
void *__wrap_malloc(size_t n);
void *__wrap_calloc(size_t n, size_t size);
void *__wrap_realloc(void *p, size_t n);

static long alloc_count;   /* allocations since the counter was reset */
static long fail_at;       /* the allocation that fails (1-based), 0: none */
static int injected;       /* a failure was injected in this run */

static int should_fail(void)
{
	if (++alloc_count == fail_at) {
		injected = 1;
		return 1;
	}
	return 0;
}

void *__wrap_malloc(size_t n)
{
	return should_fail() ? NULL : __real_malloc(n);
}

void *__wrap_calloc(size_t n, size_t size)
{
	return should_fail() ? NULL : __real_calloc(n, size);
}

void *__wrap_realloc(void *p, size_t n)
{
	return should_fail() ? NULL : __real_realloc(p, n);
}

/* The service's path for one spec: 0 done, 1 a problem (in *p). */
static int run(const char *spec, gb_problem *p)
{
	gb_job *job;
	char *text = NULL;
	size_t len = 0;
	gb_status rc;

	memset(p, 0, sizeof *p);
	job = gb_job_parse(spec, strlen(spec), p);
	if (job == NULL)
		return 1;
	rc = gb_job_run(job, NULL, NULL, &text, &len, p);
	gb_job_free(job);
	free(text);
	return rc == GB_OK ? 0 : 1;
}

static const char *const specs[] = {
	"{\"kind\":\"simulate\",\"t_end\":700,\"output\":{\"max_points\":50,"
	"\"spectrum\":{\"segments\":1}}}",
	"{\"kind\":\"simulate\",\"t_end\":3,\"integrator\":{\"error\":1e-6},"
	"\"output\":{\"max_points\":20}}",
	"{\"kind\":\"bifurcation\",\"from\":2.8,\"to\":2.9,\"count\":3,\"transient_periods\":2,"
	"\"sample_periods\":4}",
	"{\"kind\":\"bifurcation\",\"from\":2.8,\"to\":2.9,\"count\":2,\"transient_periods\":2,"
	"\"sample_periods\":4,\"mode\":\"follow\",\"lyapunov\":true}",
	"{\"kind\":\"lyapunov\",\"transient_periods\":2,\"periods\":4}",
	"{\"kind\":\"stability\"}",
	"{\"kind\":\"ihb\",\"q\":1,\"harmonics\":4}",
	"{\"kind\":\"basin\",\"model\":{\"gamma\":2.9},\"check_cells\":4,\"grid\":{"
	"\"beta\":{\"from\":-3.14159,\"to\":3.14159,\"count\":7},"
	"\"beta_dot\":{\"from\":-3,\"to\":3,\"count\":7}}}",
	"{\"kind\":\"control\",\"strategy\":{\"type\":\"delayed_feedback\",\"t_on_periods\":1},"
	"\"periods\":4,\"transient_periods\":2,\"output\":{\"max_points\":5}}",
	"{\"kind\":\"control\",\"strategy\":{\"type\":\"adaptive\",\"t_on_periods\":1},"
	"\"periods\":3,\"transient_periods\":1,\"scan\":{\"parameter\":\"epsilon\",\"from\":0,"
	"\"to\":0.01,\"count\":2}}",
};

int main(void)
{
	size_t s;

	for (s = 0; s < sizeof specs / sizeof specs[0]; s++) {
		gb_problem p;
		long total, k, step, bad = 0, ok = 0, refused = 0;

		alloc_count = 0;
		fail_at = 0;
		GB_CHECK(run(specs[s], &p) == 0, "spec %zu runs without injection: %s", s, p.detail);
		total = alloc_count;
		/* every one of the first 120 allocations (the parse, the set-up), then an even
		 * sample of some 120 (the run and the encoding) */
		step = total <= 240 ? 1 : total / 120;
		for (k = 1; k <= total; k += k < 120 ? 1 : step) {
			int r;

			alloc_count = 0;
			fail_at = k;
			injected = 0;
			r = run(specs[s], &p);
			fail_at = 0;
			if (r == 0) {
				ok++;       /* the failure was absorbed (a retry, an optional part) */
			} else if (injected && (p.status == 500 || p.status == 503) &&
				   strstr(p.detail, "memory") != NULL) {
				refused++;
			} else {
				if (bad++ < 5)
					GB_CHECK(0, "spec %zu, allocation %ld of %ld failed: status %d "
						 "(%s) %s", s, k, total, p.status, p.type, p.detail);
			}
		}
		printf("spec %zu: %ld allocations, %ld failure points tried: %ld refused out of "
		       "memory, %ld absorbed, %ld wrong\n", s, total, refused + ok + bad, refused,
		       ok, bad);
		fflush(stdout);
		GB_CHECK(bad == 0, "spec %zu: %ld failure points answered wrongly", s, bad);
	}
	return gb_test_done();
}
