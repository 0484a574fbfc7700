/*
 * serve.c: `gimbal serve`, the daemon's life: configure, recover the store, queue what
 * was queued, start the workers and the HTTP daemon, print the one "listening" line,
 * then wait for SIGINT/SIGTERM and shut down in order.
 *
 * Signals only write a byte to a pipe; the main thread does the work. Shutdown order:
 * stop accepting (quiesce); stop the workers (a running job is interrupted through its
 * progress callback and goes back to queued, to run after the restart); end the event
 * streams (every suspended connection is resumed); stop MHD; close the store.
 */
#include "server/cmd.h"

#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <jansson.h>

#include "server/crash.h"
#include "server/hot.h"
#include "server/http.h"
#include "server/log.h"
#include "server/sse.h"

static int gb_signal_pipe[2] = { -1, -1 };

static void gb_serve_on_signal(int sig)
{
	int saved = errno;
	char c = (char)sig;

	if (write(gb_signal_pipe[1], &c, 1) < 0) {
		/* Nothing to do: the pipe holds a byte already. */
	}
	errno = saved;
}

static int gb_serve_signals(void)
{
	struct sigaction sa;

	if (pipe(gb_signal_pipe) != 0)
		return -1;
	memset(&sa, 0, sizeof sa);
	sigemptyset(&sa.sa_mask);
	sa.sa_handler = SIG_IGN;
	sigaction(SIGPIPE, &sa, NULL);
	sa.sa_handler = gb_serve_on_signal;
	sa.sa_flags = SA_RESTART;
	if (sigaction(SIGINT, &sa, NULL) != 0 || sigaction(SIGTERM, &sa, NULL) != 0)
		return -1;
	return 0;
}

/* gb_store_each_queued callback: into the queue, oldest first, past the limit if need
 * be (nothing accepted is dropped). */
static int gb_serve_load(const char *id, void *ctx)
{
	return gb_queue_push(ctx, id, 1);
}

/* Block until a signal arrives; returns its number. */
static int gb_serve_wait(void)
{
	char c = 0;
	ssize_t n;

	do
		n = read(gb_signal_pipe[0], &c, 1);
	while (n < 0 && errno == EINTR);
	return (unsigned char)c;
}

int gb_serve_main(int argc, char **argv)
{
	gb_server srv = { .listen_fd = -1 };
	int rc = 1, requeued = 0, failed = 0, sig;
	char (*crashed)[GB_ID_LEN + 1] = NULL;
	size_t ncrashed = 0;
	gb_metrics metrics;
	gb_config cfg;
	char err[512];

	switch (gb_config_parse(&cfg, argc, argv, err, sizeof err)) {
	case 1:
		fputs(gb_config_usage(), stdout);
		return 0;
	case -1:
		fprintf(stderr, "gimbal serve: %s\n", err);
		return 2;
	}
	srv.cfg = &cfg;
	srv.metrics = &metrics;
	gb_log_set_json(cfg.log_json);
	/* Jansson seeds its hash tables on first use; do it here, before any thread. */
	json_object_seed(0);
	gb_metrics_init(&metrics);
	if (gb_serve_signals() != 0) {
		fprintf(stderr, "gimbal serve: cannot install signal handlers\n");
		return 1;
	}
	srv.store = gb_store_new(cfg.db, err, sizeof err);
	if (srv.store == NULL) {
		fprintf(stderr, "gimbal serve: %s\n", err);
		goto done;
	}
	if (gb_store_set_max_bytes(srv.store, cfg.store_max_bytes) != GB_STORE_OK) {
		fprintf(stderr, "gimbal serve: %s\n", gb_store_errmsg(srv.store));
		goto done;
	}
	crashed = gb_crash_read(cfg.db, &ncrashed);
	if (gb_store_recover(srv.store, GB_MAX_ATTEMPTS, GB_MAX_INTERRUPTS,
			     (const char (*)[GB_ID_LEN + 1])crashed, ncrashed, &requeued,
			     &failed) != GB_STORE_OK) {
		fprintf(stderr, "gimbal serve: %s\n", gb_store_errmsg(srv.store));
		free(crashed);
		goto done;
	}
	free(crashed);
	if (requeued > 0 || failed > 0)
		gb_log("recovered after the daemon died: %d running jobs re-queued, %d failed "
		       "(%zu named by the crash record; %d crashes or %d outside kills end a "
		       "job)", requeued, failed, ncrashed, GB_MAX_ATTEMPTS, GB_MAX_INTERRUPTS);
	if (gb_crash_install(cfg.db) != 0) {
		fprintf(stderr, "gimbal serve: cannot open the crash record %s-crash: %s\n",
			cfg.db, strerror(errno));
		goto done;
	}
	gb_crash_clear(cfg.db);
	srv.queue = gb_queue_new(cfg.max_queue);
	if (srv.queue == NULL ||
	    gb_store_each_queued(srv.store, gb_serve_load, srv.queue) != GB_STORE_OK) {
		fprintf(stderr, "gimbal serve: cannot load the queue: %s\n",
			gb_store_errmsg(srv.store));
		goto done;
	}
	srv.pool = gb_pool_new(cfg.db, cfg.workers, srv.queue, &metrics, err, sizeof err);
	if (srv.pool == NULL || gb_pool_set_launcher(srv.pool, cfg.launcher,
						     cfg.launch_min_units, cfg.db, err,
						     sizeof err) != 0) {
		fprintf(stderr, "gimbal serve: %s\n", err);
		goto done;
	}
	if (gb_pool_set_store_max_bytes(srv.pool, cfg.store_max_bytes, err, sizeof err) != 0) {
		fprintf(stderr, "gimbal serve: %s\n", err);
		goto done;
	}
	gb_pool_set_checkpoint_ms(srv.pool, cfg.checkpoint_ms);
	if (cfg.launcher[0] != '\0')
		gb_log("jobs of %zu units or more run through the launcher: %s",
		       cfg.launch_min_units, cfg.launcher);
	srv.hot = gb_hot_new();    /* NULL (out of memory): every POST goes the long way */
	srv.sse = gb_sse_new(&srv);
	if (srv.sse == NULL || gb_http_start(&srv, err, sizeof err) != 0) {
		fprintf(stderr, "gimbal serve: %s\n", srv.sse ? err : "cannot start the ticker");
		goto done;
	}
	if (gb_pool_start(srv.pool) != 0) {
		fprintf(stderr, "gimbal serve: cannot start the worker threads\n");
		goto done;
	}
	gb_log("%d workers, %zu jobs queued, store %s", cfg.workers,
	       gb_queue_depth(srv.queue), cfg.db);
	printf("gimbal: listening on http://%s%s%s:%u\n", strchr(cfg.bind, ':') ? "[" : "",
	       cfg.bind, strchr(cfg.bind, ':') ? "]" : "", gb_http_port(&srv));
	fflush(stdout);
	sig = gb_serve_wait();
	gb_log("signal %d: shutting down", sig);
	rc = 0;
done:
	gb_http_quiesce(&srv);
	if (srv.pool != NULL)
		gb_pool_stop(srv.pool);
	if (srv.sse != NULL)
		gb_sse_shutdown(srv.sse);
	gb_http_stop(&srv);
	gb_sse_free(srv.sse);
	gb_pool_free(srv.pool);
	gb_queue_free(srv.queue);
	gb_store_free(srv.store);
	gb_hot_free(srv.hot);
	if (rc == 0)
		gb_log("stopped");
	return rc;
}
