/* metrics.c: Prometheus exposition of the counters in metrics.h. */
#include "server/metrics.h"

#include <stdio.h>
#include <string.h>

#include "api/api.h"

/* Upper bounds of the buckets, seconds (the last, +Inf, is implied). */
static const double gb_metrics_le[GB_METRICS_BUCKETS - 1] = {
	0.01, 0.05, 0.1, 0.5, 1, 5, 10, 30, 60, 300, 1800, 3600
};

static void gb_histogram_init(gb_histogram *h)
{
	int i;

	for (i = 0; i < GB_METRICS_BUCKETS; i++)
		atomic_init(&h->bucket[i], 0);
	atomic_init(&h->sum_us, 0);
	atomic_init(&h->count, 0);
}

static void gb_histogram_add(gb_histogram *h, double seconds)
{
	int i = 0;

	if (!(seconds >= 0))
		seconds = 0;
	while (i < GB_METRICS_BUCKETS - 1 && seconds > gb_metrics_le[i])
		i++;
	atomic_fetch_add(&h->bucket[i], 1);
	atomic_fetch_add(&h->sum_us, (unsigned long long)(seconds * 1e6));
	atomic_fetch_add(&h->count, 1);
}

/* The _bucket, _sum and _count lines of h (labels: "" or "kind=\"x\","). */
static void gb_histogram_render(gb_buf *b, const char *name, const char *labels,
				gb_histogram *h)
{
	unsigned long cum = 0;
	int i;

	for (i = 0; i < GB_METRICS_BUCKETS; i++) {
		cum += atomic_load(&h->bucket[i]);
		if (i < GB_METRICS_BUCKETS - 1)
			gb_buf_printf(b, "%s_bucket{%sle=\"%g\"} %lu\n", name, labels,
				      gb_metrics_le[i], cum);
		else
			gb_buf_printf(b, "%s_bucket{%sle=\"+Inf\"} %lu\n", name, labels, cum);
	}
	if (labels[0] != '\0') {
		char l[64];
		size_t n = strlen(labels);

		/* "kind=\"x\"," without its comma */
		snprintf(l, sizeof l, "%.*s", (int)(n - 1), labels);
		gb_buf_printf(b, "%s_sum{%s} %.6f\n%s_count{%s} %lu\n", name, l,
			      (double)atomic_load(&h->sum_us) * 1e-6, name, l,
			      atomic_load(&h->count));
	} else {
		gb_buf_printf(b, "%s_sum %.6f\n%s_count %lu\n", name,
			      (double)atomic_load(&h->sum_us) * 1e-6, name,
			      atomic_load(&h->count));
	}
}

/* The index of kind in gb_job_kinds, or the "other" slot. */
static int gb_metrics_kind(const char *kind)
{
	int i;

	for (i = 0; gb_job_kinds[i] != NULL && i < GB_METRICS_KINDS - 1; i++)
		if (kind != NULL && strcmp(kind, gb_job_kinds[i]) == 0)
			return i;
	return GB_METRICS_KINDS - 1;
}

void gb_metrics_run_time(gb_metrics *m, const char *kind, double seconds)
{
	gb_histogram_add(&m->run_by_kind[gb_metrics_kind(kind)], seconds);
}

void gb_metrics_queue_wait(gb_metrics *m, double seconds)
{
	gb_histogram_add(&m->queue_wait, seconds);
}

void gb_metrics_init(gb_metrics *m)
{
	int i;

	atomic_init(&m->cache_hits, 0);
	atomic_init(&m->submitted, 0);
	for (i = 0; i < GB_STATE_COUNT; i++)
		atomic_init(&m->completed[i], 0);
	for (i = 0; i < GB_HTTP_CODES; i++)
		atomic_init(&m->http[i], 0);
	atomic_init(&m->duration_us, 0);
	atomic_init(&m->duration_count, 0);
	for (i = 0; i < GB_METRICS_KINDS; i++)
		gb_histogram_init(&m->run_by_kind[i]);
	gb_histogram_init(&m->queue_wait);
}

void gb_metrics_http(gb_metrics *m, unsigned code)
{
	if (code < GB_HTTP_CODES)
		atomic_fetch_add(&m->http[code], 1);
}

void gb_metrics_completed(gb_metrics *m, gb_state st, double seconds)
{
	if (st < 0 || st >= GB_STATE_COUNT)
		return;
	atomic_fetch_add(&m->completed[st], 1);
	if (seconds < 0)
		return;
	atomic_fetch_add(&m->duration_us, (unsigned long long)(seconds > 0 ? seconds * 1e6 : 0));
	atomic_fetch_add(&m->duration_count, 1);
}

/* HELP and TYPE lines of one metric family. */
static void gb_metrics_head(gb_buf *b, const char *name, const char *type, const char *help)
{
	gb_buf_printf(b, "# HELP %s %s\n# TYPE %s %s\n", name, help, name, type);
}

int gb_metrics_render(gb_metrics *m, gb_buf *b, const gb_metrics_now *now)
{
	static const gb_state ends[] = { GB_STATE_DONE, GB_STATE_FAILED, GB_STATE_CANCELLED };
	unsigned long n;
	size_t i;

	gb_metrics_head(b, "gimbal_queue_depth", "gauge", "Jobs waiting in the in-memory queue.");
	gb_buf_printf(b, "gimbal_queue_depth %zu\n", now->queue_depth);
	gb_metrics_head(b, "gimbal_jobs", "gauge", "Jobs in the store, by status.");
	for (i = 0; i < GB_STATE_COUNT; i++)
		gb_buf_printf(b, "gimbal_jobs{status=\"%s\"} %lld\n",
			      gb_state_str((gb_state)i), now->jobs[i]);
	gb_metrics_head(b, "gimbal_workers", "gauge", "Worker threads.");
	gb_buf_printf(b, "gimbal_workers %d\n", now->workers);
	gb_metrics_head(b, "gimbal_tasks_running", "gauge",
			"Tasks of running jobs being run by a worker now.");
	gb_buf_printf(b, "gimbal_tasks_running %zu\n", now->tasks_running);
	gb_metrics_head(b, "gimbal_tasks_completed_total", "counter",
			"Tasks that ran to success (a job of n tasks counts n).");
	gb_buf_printf(b, "gimbal_tasks_completed_total %lu\n", now->tasks_completed);
	gb_metrics_head(b, "gimbal_cache_hits_total", "counter",
			"Submissions answered from the store without computing.");
	gb_buf_printf(b, "gimbal_cache_hits_total %lu\n", atomic_load(&m->cache_hits));
	gb_metrics_head(b, "gimbal_jobs_submitted_total", "counter",
			"Submissions that queued a job (new or re-queued).");
	gb_buf_printf(b, "gimbal_jobs_submitted_total %lu\n", atomic_load(&m->submitted));
	gb_metrics_head(b, "gimbal_jobs_completed_total", "counter",
			"Jobs that ended, by final status.");
	for (i = 0; i < sizeof ends / sizeof ends[0]; i++)
		gb_buf_printf(b, "gimbal_jobs_completed_total{status=\"%s\"} %lu\n",
			      gb_state_str(ends[i]), atomic_load(&m->completed[ends[i]]));
	gb_metrics_head(b, "gimbal_job_duration_seconds", "summary",
			"Wall time of job runs that ended (jobs cancelled before running excluded).");
	gb_buf_printf(b, "gimbal_job_duration_seconds_sum %.6f\n",
		      (double)atomic_load(&m->duration_us) * 1e-6);
	gb_buf_printf(b, "gimbal_job_duration_seconds_count %lu\n",
		      atomic_load(&m->duration_count));
	gb_metrics_head(b, "gimbal_job_run_seconds", "histogram",
			"Wall time of job runs that ended, by kind (from the claim to the end).");
	for (i = 0; i < GB_METRICS_KINDS; i++) {
		int known = i < GB_METRICS_KINDS - 1 && gb_job_kinds[i] != NULL;
		char labels[48];

		if (!known && i < GB_METRICS_KINDS - 1)
			continue;       /* slots past the kinds of this build */
		snprintf(labels, sizeof labels, "kind=\"%s\",", known ? gb_job_kinds[i]
									: "other");
		gb_histogram_render(b, "gimbal_job_run_seconds", labels, &m->run_by_kind[i]);
	}
	gb_metrics_head(b, "gimbal_job_queue_wait_seconds", "histogram",
			"Time from entering the queue (submission, or the daemon's start for jobs "
			"queued before it) to a worker's claim.");
	gb_histogram_render(b, "gimbal_job_queue_wait_seconds", "", &m->queue_wait);
	gb_metrics_head(b, "gimbal_http_requests_total", "counter",
			"HTTP responses sent, by status code.");
	for (i = 0; i < GB_HTTP_CODES; i++) {
		n = atomic_load(&m->http[i]);
		if (n > 0)
			gb_buf_printf(b, "gimbal_http_requests_total{code=\"%zu\"} %lu\n", i, n);
	}
	return b->failed ? -1 : 0;
}
