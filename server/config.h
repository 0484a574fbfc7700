/*
 * config.h: the settings of `gimbal serve`, from flags and environment variables (a flag
 * wins over its variable, a variable over the default), validated once here so that the
 * rest of the server can trust them.
 */
#ifndef GB_CONFIG_H
#define GB_CONFIG_H

#include <stddef.h>
#include <sys/socket.h>

typedef struct gb_config {
	char bind[256];                  /* --bind / GIMBAL_BIND: address as given */
	struct sockaddr_storage addr;    /* bind resolved, with the port */
	socklen_t addr_len;              /* bytes of addr in use */
	int ipv6;                        /* addr is IPv6 */
	unsigned port;                   /* --port / GIMBAL_PORT: 0 lets the OS pick */
	char db[1024];                   /* --db / GIMBAL_DB: SQLite file */
	int workers;                     /* --workers / GIMBAL_WORKERS */
	size_t max_queue;                /* --max-queue / GIMBAL_MAX_QUEUE: queued ids */
	size_t max_body;                 /* --max-body / GIMBAL_MAX_BODY: request bytes */
	char token[256];                 /* --token / GIMBAL_TOKEN: "" for no auth */
	unsigned max_connections;        /* --max-connections / GIMBAL_MAX_CONNECTIONS */
	unsigned timeout;                /* --timeout / GIMBAL_TIMEOUT: idle seconds */
	char token_file[1024];           /* --token-file / GIMBAL_TOKEN_FILE: token read from
					  * its first line into token ("" for none) */
	char allow_origin[1024];         /* --allow-origin / GIMBAL_ALLOW_ORIGIN: origins
					  * (comma-separated, or "*") besides the page's own
					  * that may use the API from a browser; "" = same
					  * origin only */
	char hosts[1024];                /* --host / GIMBAL_HOST: names (comma-separated) the
					  * Host header may carry besides IP literals and
					  * localhost (DNS rebinding guard) */
	unsigned max_per_client;         /* --max-connections-per-client: connections one
					  * address may hold (0 = 3/4 of max_connections) */
	unsigned request_deadline;       /* --request-deadline: seconds the whole request head
					  * and body may take to arrive */
	unsigned long long store_max_bytes; /* --store-max-bytes: cap of the store file
					  * (0: none but the disk's) */
	char launcher[1024];             /* --launcher / GIMBAL_LAUNCHER: command (sh syntax)
					  * that runs big jobs, "" for none (server/launch.h) */
	int log_json;                    /* --log-format / GIMBAL_LOG_FORMAT: json lines (1)
					  * or text (0) on stderr (server/log.h) */
	size_t launch_min_units;         /* --launch-min-units / GIMBAL_LAUNCH_MIN_UNITS: units
					  * (gb_job_nunits) from which a job goes to it */
	unsigned checkpoint_ms;          /* --checkpoint-ms / GIMBAL_CHECKPOINT_MS: least time
					  * between two checkpoints of a single-task job (0:
					  * none; api.h's gb_task_sink) */
} gb_config;

/*
 * Fill c from the environment and argv (the arguments after "serve"). 0 on success;
 * 1 when --help was asked for; -1 with a message in err for a bad flag or value.
 */
int gb_config_parse(gb_config *c, int argc, char **argv, char *err, size_t errsize);
/* The usage text of serve. */
const char *gb_config_usage(void);
/* GIMBAL_DB when set and not empty, else "./gimbal.db". */
const char *gb_config_db_default(void);

#endif
