/*
 * test_cancel.c: cancel of a running job of every kind, timed in-process through the
 * progress callback (what the daemon's worker does on DELETE and on SIGTERM).
 *
 * Each case runs gb_job_run on one spec with a progress function that asks to stop from
 * a set instant on (t_start + delay, as a flag set by another thread at that instant
 * would); the latency is the time from that instant to the return, which must be
 * GB_ECANCELED (so the job was still running then). The jobs are chosen to run for
 * minutes uncancelled: a long simulate, a bifurcation sweep, a long Lyapunov average, a
 * stability chart, ihb at the size limit (N = 2048: the guess, the assembly and the
 * blocked LU of 8194 unknowns, cancelled at two instants), the shooting method at q = 64,
 * continuations on the ihb and the shooting equations, and control jobs (a delay
 * system, a dither at the stop cap, a scan).
 *
 * The goal is 100 ms; the assertion is 1 s (a loaded 2-core machine and the asan build
 * stretch every piece between two checks several times), and each latency is printed.
 * Also: a job at the size limit reports progress > 0 before its first cancel instant.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "api/api.h"
#include "tests/test.h"

#define LATENCY_MAX 1.0   /* s: the assertion (the goal is 0.1 s) */

static double now(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct flag {
	double at;        /* the instant the stop is asked from */
	double after;     /* > 0: instead, that long after the fraction first reaches 0.1
			   * (a continuation's part: api/ihb.c reports the solution into
			   * [0, 0.1] and the continuation after it into [0.1, 1]) */
	double f;         /* the last fraction */
	double fmax;      /* the largest fraction reported before it */
	long calls;       /* calls of progress */
	double gap;       /* the longest time between two calls (or from the start) */
	double last;      /* the last call */
	double seen;      /* the first call at or after at (0: none) */
} flag;

static int on_progress(double f, void *ctx)
{
	flag *g = ctx;
	double t = now();

	g->calls++;
	if (t - g->last > g->gap && t < g->at)
		g->gap = t - g->last;
	g->last = t;
	if (g->after > 0 && f >= 0.1) {
		g->at = t + g->after;
		g->after = 0;
	}
	g->f = f;
	if (t < g->at) {
		if (f > g->fmax)
			g->fmax = f;
		return 0;
	}
	if (g->seen == 0)
		g->seen = t;
	return 1;
}

static const char *q(const char *s)
{
	static char buf[1024];
	size_t i;

	for (i = 0; s[i] != '\0' && i + 1 < sizeof buf; i++)
		buf[i] = s[i] == '\'' ? '"' : s[i];
	buf[i] = '\0';
	return buf;
}

static void one_ex(const char *name, const char *spec, double delay, double after,
		   int want_progress)
{
	gb_problem p;
	const char *text = q(spec);
	gb_job *job = gb_job_parse(text, strlen(text), &p);
	char *result = NULL;
	size_t len = 0;
	flag g = { 0, after, 0, 0, 0, 0, 0, 0 };
	double t0, t1;
	gb_status rc;

	GB_CHECK(job != NULL, "%s: parse: %s", name, job == NULL ? p.detail : "");
	if (job == NULL)
		return;
	t0 = g.last = now();
	g.at = after > 0 ? t0 + 1e9 : t0 + delay;
	rc = gb_job_run(job, on_progress, &g, &result, &len, &p);
	t1 = now();
	printf("%-36s cancel at %5.1f s: returned after %7.1f ms (seen by progress after "
	       "%6.1f ms; %6ld calls, longest gap before %6.1f ms, progress %.3g)\n", name,
	       g.at - t0, 1e3 * (t1 - g.at), g.seen > 0 ? 1e3 * (g.seen - g.at) : -1.0, g.calls,
	       1e3 * g.gap, g.fmax);
	fflush(stdout);
	GB_CHECK(rc == GB_ECANCELED, "%s: status %d (not cancelled: did it end before %.1f s?)",
		 name, (int)rc, delay);
	GB_CHECK(t1 - g.at <= LATENCY_MAX, "%s: cancelled %.3f s after the flag (> %.1f s)", name,
		 t1 - g.at, LATENCY_MAX);
	if (want_progress)
		GB_CHECK(g.fmax > 0, "%s: no progress > 0 in the first %.1f s", name, delay);
	free(result);
	gb_job_free(job);
}

static void one(const char *name, const char *spec, double delay, int want_progress)
{
	one_ex(name, spec, delay, 0, want_progress);
}

/* Wall time of a whole uncancelled run of spec (to cancel it half way, on any machine). */
static double duration(const char *spec)
{
	gb_problem p;
	const char *text = q(spec);
	gb_job *job = gb_job_parse(text, strlen(text), &p);
	char *result = NULL;
	size_t len = 0;
	double t0 = now();

	if (job == NULL)
		return 0;
	gb_job_run(job, NULL, NULL, &result, &len, &p);
	free(result);
	gb_job_free(job);
	return now() - t0;
}

int main(int argc, char **argv)
{
	const int quick = argc > 1 && strcmp(argv[1], "--quick") == 0;

	one("simulate rk4 t_end 5000 h 2e-4", "{'kind':'simulate','t_end':5000,"
	    "'integrator':{'method':'rk4','h':0.0002}}", 0.3, 1);
	one("bifurcation 1000 values x 4064 periods", "{'kind':'bifurcation','count':1000,"
	    "'transient_periods':4000}", 0.3, 0);
	one("lyapunov 1e6 periods", "{'kind':'lyapunov','periods':1000000}", 0.3, 0);
	one("stability chart 201 x 201", "{'kind':'stability','chart':{'gamma':{'from':0,"
	    "'to':3,'count':201},'eta':{'from':0.05,'to':0.5,'count':201}}}", 0.3, 0);
	one("ihb N 2048 (guess)", "{'kind':'ihb','harmonics':2048}", 0.3, 1);
	if (!quick)
		one("ihb N 2048 (assembly, LU)", "{'kind':'ihb','harmonics':2048}", 4.0, 1);
	one("ihb shooting q 64", "{'kind':'ihb','method':'shooting','q':64}", 0.3, 0);
	if (!quick) {
		/* half way through the whole run (a fixed 2 s was past its end on a quiet
		 * machine) */
		double d = duration("{'kind':'ihb','method':'shooting','q':64}");

		one("ihb shooting q 64 (half way)", "{'kind':'ihb','method':'shooting','q':64}",
		    d > 0.6 ? 0.5 * d : 0.3, 1);
	}
	/* basin: a 151^3 grid in its node images, a 303^2 scene (lazy) in its interpolated
	 * map, the same scene by direct integration in its settling (about a minute of
	 * integration); one thread, so the crew's one task waits for none */
	one("basin 151^3 micm (node images)", "{'kind':'basin','grid':{'x1':{'from':-2,"
	    "'to':2,'count':151},'beta':{'from':-3.14159,'to':3.14159,'count':151},"
	    "'beta_dot':{'from':-3,'to':3,'count':151}}}", 0.3, 1);
	one("basin 303^2 lazy (map)", "{'kind':'basin','grid':{'beta':{'from':-3.14159,"
	    "'to':3.14159,'count':303},'beta_dot':{'from':-3,'to':3,'count':303}}}", 0.3, 0);
	if (!quick)
		one("basin 303^2 direct (settling)", "{'kind':'basin','method':'direct','grid':"
		    "{'beta':{'from':-3.14159,'to':3.14159,'count':303},'beta_dot':{'from':-3,"
		    "'to':3,'count':303}}}", 2.0, 1);
	/* control: delayed feedback (a delay system with its tangent history) 0.3 s in
	 * (its target's shooting or the run) and 1.5 s in (the controlled run); a dither at
	 * the stop cap (2e7 switches); a scan of 101 gains (its rows) */
	one("control delayed feedback 1e5 periods", "{'kind':'control','model':{'gamma':"
	    "3.077},'strategy':{'type':'delayed_feedback','gain':0.05},'periods':100000}",
	    0.3, 1);
	if (!quick)
		one("control delayed feedback (the run)", "{'kind':'control','model':{'gamma':"
		    "3.077},'strategy':{'type':'delayed_feedback','gain':0.05},'periods':"
		    "100000}", 1.5, 1);
	one("control dither 2e7 stops", "{'kind':'control','strategy':{'type':'dither',"
	    "'frequency':600},'periods':300}", 0.3, 1);
	one("control scan of 101 gains", "{'kind':'control','model':{'gamma':3.077},"
	    "'strategy':{'type':'delayed_feedback'},'periods':10000,'scan':{'parameter':"
	    "'gain','from':0,'to':0.5,'count':101}}", 0.3, 0);
	/* The continuations: 0.5 s into the branch (its progress from 0.1 on). */
	one_ex("ihb N 128 continuation on ihb", "{'kind':'ihb','harmonics':128,'model':{"
	       "'gamma':2.9},'initial':[-2,-3,-2],'continuation':{'from':2.86,'to':3.08,"
	       "'on':'ihb','max_points':2000,'max_step':0.002}}", 0, 0.5, 1);
	one_ex("ihb continuation on shooting", "{'kind':'ihb','method':'shooting','model':{"
	       "'gamma':2.9},'initial':[-2,-3,-2],'continuation':{'from':2.86,'to':3.08,"
	       "'max_points':2000,'max_step':0.0005,'max_period':16}}", 0, 0.5, 1);
	return gb_test_done();
}
