/*
 * config.c: flags and environment of `gimbal serve` (see config.h). The table below is
 * the one list of options; each has a flag, a variable and a setter that checks range.
 */
#include "server/config.h"

#include <errno.h>
#include <netdb.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

typedef int (*gb_opt_set)(gb_config *c, const char *v, char *err, size_t errsize);

typedef struct gb_opt {
	const char *flag;   /* "--port" */
	const char *env;    /* "GIMBAL_PORT" */
	gb_opt_set set;     /* parse and check v into c */
} gb_opt;

/* Whole-string unsigned integer in [lo, hi]. 0 or -1. */
static int gb_parse_uint(const char *v, unsigned long long lo, unsigned long long hi,
			 unsigned long long *out)
{
	char *end;

	if (v[0] < '0' || v[0] > '9')
		return -1;
	errno = 0;
	*out = strtoull(v, &end, 10);
	if (errno != 0 || *end != '\0' || *out < lo || *out > hi)
		return -1;
	return 0;
}

#define GB_UINT_SETTER(name, field, type, lo, hi, what)                                 \
	static int name(gb_config *c, const char *v, char *err, size_t errsize)          \
	{                                                                                \
		unsigned long long x;                                                    \
		if (gb_parse_uint(v, lo, hi, &x) != 0) {                                 \
			snprintf(err, errsize, "%s must be an integer in [%llu, %llu], "  \
				 "not '%s'", what, (unsigned long long)(lo),              \
				 (unsigned long long)(hi), v);                            \
			return -1;                                                       \
		}                                                                        \
		c->field = (type)x;                                                      \
		return 0;                                                                \
	}

GB_UINT_SETTER(gb_set_port, port, unsigned, 0, 65535, "port")
GB_UINT_SETTER(gb_set_workers, workers, int, 1, 1024, "workers")
GB_UINT_SETTER(gb_set_max_queue, max_queue, size_t, 1, 10000000, "max-queue")
GB_UINT_SETTER(gb_set_max_body, max_body, size_t, 1, 1ULL << 30, "max-body")
GB_UINT_SETTER(gb_set_max_conn, max_connections, unsigned, 1, 65536, "max-connections")
GB_UINT_SETTER(gb_set_timeout, timeout, unsigned, 1, 86400, "timeout")
GB_UINT_SETTER(gb_set_per_client, max_per_client, unsigned, 1, 65536,
	       "max-connections-per-client")
GB_UINT_SETTER(gb_set_deadline, request_deadline, unsigned, 1, 86400, "request-deadline")
GB_UINT_SETTER(gb_set_store_max, store_max_bytes, unsigned long long, 0, 1ULL << 50,
	       "store-max-bytes")
GB_UINT_SETTER(gb_set_launch_min, launch_min_units, size_t, 1, 100000000, "launch-min-units")
GB_UINT_SETTER(gb_set_ckpt_ms, checkpoint_ms, unsigned, 0, 86400000, "checkpoint-ms")

static int gb_set_text(char *dst, size_t size, const char *v, const char *what,
		       char *err, size_t errsize)
{
	if (v[0] == '\0' || strlen(v) >= size) {
		snprintf(err, errsize, "%s must be between 1 and %zu characters", what, size - 1);
		return -1;
	}
	memcpy(dst, v, strlen(v) + 1);
	return 0;
}

static int gb_set_bind(gb_config *c, const char *v, char *err, size_t errsize)
{
	return gb_set_text(c->bind, sizeof c->bind, v, "bind", err, errsize);
}

static int gb_set_db(gb_config *c, const char *v, char *err, size_t errsize)
{
	return gb_set_text(c->db, sizeof c->db, v, "db", err, errsize);
}

/* A bearer token is token68: visible ASCII without spaces. */
static int gb_set_token(gb_config *c, const char *v, char *err, size_t errsize)
{
	const char *p;

	for (p = v; *p != '\0'; p++)
		if (*p <= ' ' || *p > '~') {
			snprintf(err, errsize, "token must be visible ASCII without spaces");
			return -1;
		}
	return gb_set_text(c->token, sizeof c->token, v, "token", err, errsize);
}

static int gb_set_token_file(gb_config *c, const char *v, char *err, size_t errsize)
{
	return gb_set_text(c->token_file, sizeof c->token_file, v, "token-file", err, errsize);
}

/* A list of names or origins: visible ASCII, comma-separated, no spaces. */
static int gb_set_list(char *dst, size_t size, const char *v, const char *what, char *err,
		       size_t errsize)
{
	const char *p;

	for (p = v; *p != '\0'; p++)
		if (*p <= ' ' || *p > '~') {
			snprintf(err, errsize, "%s must be a comma-separated list without spaces",
				 what);
			return -1;
		}
	return gb_set_text(dst, size, v, what, err, errsize);
}

static int gb_set_origin(gb_config *c, const char *v, char *err, size_t errsize)
{
	return gb_set_list(c->allow_origin, sizeof c->allow_origin, v, "allow-origin", err,
			   errsize);
}

static int gb_set_hosts(gb_config *c, const char *v, char *err, size_t errsize)
{
	return gb_set_list(c->hosts, sizeof c->hosts, v, "host", err, errsize);
}

static int gb_set_launcher(gb_config *c, const char *v, char *err, size_t errsize)
{
	return gb_set_text(c->launcher, sizeof c->launcher, v, "launcher", err, errsize);
}

static int gb_set_log_format(gb_config *c, const char *v, char *err, size_t errsize)
{
	if (strcmp(v, "json") != 0 && strcmp(v, "text") != 0) {
		snprintf(err, errsize, "log-format must be text or json, not '%s'", v);
		return -1;
	}
	c->log_json = strcmp(v, "json") == 0;
	return 0;
}

static const gb_opt gb_opts[] = {
	{ "--bind", "GIMBAL_BIND", gb_set_bind },
	{ "--port", "GIMBAL_PORT", gb_set_port },
	{ "--db", "GIMBAL_DB", gb_set_db },
	{ "--workers", "GIMBAL_WORKERS", gb_set_workers },
	{ "--max-queue", "GIMBAL_MAX_QUEUE", gb_set_max_queue },
	{ "--max-body", "GIMBAL_MAX_BODY", gb_set_max_body },
	{ "--token", "GIMBAL_TOKEN", gb_set_token },
	{ "--max-connections", "GIMBAL_MAX_CONNECTIONS", gb_set_max_conn },
	{ "--timeout", "GIMBAL_TIMEOUT", gb_set_timeout },
	{ "--token-file", "GIMBAL_TOKEN_FILE", gb_set_token_file },
	{ "--allow-origin", "GIMBAL_ALLOW_ORIGIN", gb_set_origin },
	{ "--host", "GIMBAL_HOST", gb_set_hosts },
	{ "--max-connections-per-client", "GIMBAL_MAX_CONNECTIONS_PER_CLIENT", gb_set_per_client },
	{ "--request-deadline", "GIMBAL_REQUEST_DEADLINE", gb_set_deadline },
	{ "--store-max-bytes", "GIMBAL_STORE_MAX_BYTES", gb_set_store_max },
	{ "--launcher", "GIMBAL_LAUNCHER", gb_set_launcher },
	{ "--launch-min-units", "GIMBAL_LAUNCH_MIN_UNITS", gb_set_launch_min },
	{ "--log-format", "GIMBAL_LOG_FORMAT", gb_set_log_format },
	{ "--checkpoint-ms", "GIMBAL_CHECKPOINT_MS", gb_set_ckpt_ms },
};

#define GB_NOPTS (sizeof gb_opts / sizeof gb_opts[0])

const char *gb_config_usage(void)
{
	return "usage: gimbal serve [flags]\n"
	       "  --bind ADDR            address to listen on (GIMBAL_BIND, 127.0.0.1)\n"
	       "  --port N               TCP port, 0 = any free (GIMBAL_PORT, 8080)\n"
	       "  --db PATH              SQLite store (GIMBAL_DB, ./gimbal.db)\n"
	       "  --workers N            worker threads (GIMBAL_WORKERS, online cores)\n"
	       "  --max-queue N          queued jobs before 503 (GIMBAL_MAX_QUEUE, 1000)\n"
	       "  --max-body BYTES       request body limit (GIMBAL_MAX_BODY, 1048576)\n"
	       "  --token-file PATH      require Authorization: Bearer TOKEN on /v1, TOKEN the\n"
	       "                         first line of PATH (GIMBAL_TOKEN_FILE, none)\n"
	       "  --token TOKEN          the same with the token itself (GIMBAL_TOKEN; a flag is\n"
	       "                         visible to every local user in ps: prefer the file)\n"
	       "  --allow-origin LIST    web origins besides the page's own whose scripts may\n"
	       "                         call the API, comma-separated, or * (GIMBAL_ALLOW_ORIGIN,\n"
	       "                         none: same origin only)\n"
	       "  --host NAMES           host names the Host header may carry besides IP\n"
	       "                         literals and localhost (GIMBAL_HOST, none)\n"
	       "  --max-connections N    concurrent connections (GIMBAL_MAX_CONNECTIONS, 256)\n"
	       "  --timeout SECONDS      idle connection timeout (GIMBAL_TIMEOUT, 60)\n"
	       "  --max-connections-per-client N\n"
	       "                         connections one address may hold; past it its\n"
	       "                         longest idle one is closed (none idle: the new one\n"
	       "                         is refused); from 7/8 of --max-connections open on,\n"
	       "                         the longest idle one of any address\n"
	       "                         (GIMBAL_MAX_CONNECTIONS_PER_CLIENT, 3/4 of the limit)\n"
	       "  --request-deadline SECONDS\n"
	       "                         time the whole request head and body may take\n"
	       "                         (GIMBAL_REQUEST_DEADLINE, 30)\n"
	       "  --store-max-bytes BYTES\n"
	       "                         cap of the store file; a result past it fails its\n"
	       "                         job with 507 store-full, as a full disk does\n"
	       "                         (GIMBAL_STORE_MAX_BYTES, 0: no cap)\n"
	       "  --launcher CMD         run jobs of at least --launch-min-units units as\n"
	       "                         CMD GIMBAL run --mpi --db DB SPEC (sh syntax, e.g.\n"
	       "                         'mpirun -np 64' or deploy/launch-slurm.sh; GIMBAL_LAUNCHER,\n"
	       "                         none: every job runs on the workers)\n"
	       "  --launch-min-units N   units from which a job is launched\n"
	       "                         (GIMBAL_LAUNCH_MIN_UNITS, 64)\n"
	       "  --checkpoint-ms MS     a long single-task job (an ihb continuation, a long\n"
	       "                         simulate run) keeps its state in the store at most\n"
	       "                         this often, so that a restart goes on from there\n"
	       "                         (GIMBAL_CHECKPOINT_MS, 5000; 0: no checkpoints)\n"
	       "  --log-format text|json stderr lines as text or JSON objects with job and\n"
	       "                         request ids, one line per request (GIMBAL_LOG_FORMAT,\n"
	       "                         text)\n";
}

const char *gb_config_db_default(void)
{
	const char *v = getenv("GIMBAL_DB");
	return (v != NULL && v[0] != '\0') ? v : "./gimbal.db";
}

/* Resolve bind and port into c->addr. */
static int gb_config_resolve(gb_config *c, char *err, size_t errsize)
{
	struct addrinfo hints, *res = NULL;
	char port[16];
	int rc;

	memset(&hints, 0, sizeof hints);
	hints.ai_family = AF_UNSPEC;
	hints.ai_socktype = SOCK_STREAM;
	hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
	snprintf(port, sizeof port, "%u", c->port);
	rc = getaddrinfo(c->bind, port, &hints, &res);
	if (rc != 0 || res == NULL || res->ai_addrlen > sizeof c->addr) {
		snprintf(err, errsize, "bind address '%s': %s", c->bind,
			 rc != 0 ? gai_strerror(rc) : "not usable");
		if (res != NULL)
			freeaddrinfo(res);
		return -1;
	}
	memcpy(&c->addr, res->ai_addr, res->ai_addrlen);
	c->addr_len = res->ai_addrlen;
	c->ipv6 = res->ai_family == AF_INET6;
	freeaddrinfo(res);
	return 0;
}

/* Default value of every option. */
static void gb_config_defaults(gb_config *c)
{
	long cores = sysconf(_SC_NPROCESSORS_ONLN);

	memset(c, 0, sizeof *c);
	snprintf(c->bind, sizeof c->bind, "127.0.0.1");
	c->port = 8080;
	snprintf(c->db, sizeof c->db, "%s", "./gimbal.db");
	c->workers = cores > 0 ? (cores > 1024 ? 1024 : (int)cores) : 1;
	c->max_queue = 1000;
	c->max_body = 1048576;
	c->max_connections = 256;
	c->timeout = 60;
	c->request_deadline = 30;
	c->launch_min_units = 64;
	c->checkpoint_ms = 5000;
}

/* The token from c->token_file's first line (trailing blanks and CR/LF dropped). */
static int gb_config_read_token(gb_config *c, char *err, size_t errsize)
{
	char line[sizeof c->token + 2], msg[256];
	FILE *f = fopen(c->token_file, "r");
	size_t n;

	if (f == NULL) {
		snprintf(err, errsize, "--token-file: cannot open '%s': %s", c->token_file,
			 strerror(errno));
		return -1;
	}
	if (fgets(line, sizeof line, f) == NULL)
		line[0] = '\0';
	fclose(f);
	n = strlen(line);
	while (n > 0 && (line[n - 1] == '\n' || line[n - 1] == '\r' || line[n - 1] == ' ' ||
			 line[n - 1] == '\t'))
		line[--n] = '\0';
	if (n == 0 || n >= sizeof c->token) {
		snprintf(err, errsize, "--token-file: the first line of '%s' must hold a token "
			 "of 1 to %zu characters", c->token_file, sizeof c->token - 1);
		return -1;
	}
	if (gb_set_token(c, line, msg, sizeof msg) != 0) {
		snprintf(err, errsize, "--token-file '%s': %s", c->token_file, msg);
		return -1;
	}
	return 0;
}

int gb_config_parse(gb_config *c, int argc, char **argv, char *err, size_t errsize)
{
	char msg[512];
	const char *v, *eq;
	size_t i, n;
	int a;

	gb_config_defaults(c);
	for (i = 0; i < GB_NOPTS; i++) {
		v = getenv(gb_opts[i].env);
		if (v == NULL || v[0] == '\0')
			continue;
		if (gb_opts[i].set(c, v, msg, sizeof msg) != 0) {
			snprintf(err, errsize, "%s: %s", gb_opts[i].env, msg);
			return -1;
		}
	}
	for (a = 0; a < argc; a++) {
		if (strcmp(argv[a], "--help") == 0 || strcmp(argv[a], "-h") == 0)
			return 1;
		eq = strchr(argv[a], '=');
		n = eq ? (size_t)(eq - argv[a]) : strlen(argv[a]);
		for (i = 0; i < GB_NOPTS; i++)
			if (strlen(gb_opts[i].flag) == n && strncmp(argv[a], gb_opts[i].flag, n) == 0)
				break;
		if (i == GB_NOPTS) {
			snprintf(err, errsize, "unknown flag '%s' (see gimbal serve --help)", argv[a]);
			return -1;
		}
		if (eq == NULL && a + 1 >= argc) {
			snprintf(err, errsize, "%s needs a value", gb_opts[i].flag);
			return -1;
		}
		v = eq ? eq + 1 : argv[++a];
		if (gb_opts[i].set(c, v, msg, sizeof msg) != 0) {
			snprintf(err, errsize, "%s: %s", gb_opts[i].flag, msg);
			return -1;
		}
	}
	if (c->token_file[0] != '\0') {
		if (c->token[0] != '\0') {
			snprintf(err, errsize, "give either --token-file or --token, not both");
			return -1;
		}
		if (gb_config_read_token(c, err, errsize) != 0)
			return -1;
	}
	if (c->max_per_client == 0)
		c->max_per_client = c->max_connections - c->max_connections / 4;
	return gb_config_resolve(c, err, errsize);
}
