/* metrics.c: Prometheus exposition of the counters in metrics.h. */
#include "server/metrics.h"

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
	gb_metrics_head(b, "gimbal_http_requests_total", "counter",
			"HTTP responses sent, by status code.");
	for (i = 0; i < GB_HTTP_CODES; i++) {
		n = atomic_load(&m->http[i]);
		if (n > 0)
			gb_buf_printf(b, "gimbal_http_requests_total{code=\"%zu\"} %lu\n", i, n);
	}
	return b->failed ? -1 : 0;
}
