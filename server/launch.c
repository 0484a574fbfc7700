/* launch.c: running a job through the configured launcher (see launch.h). */
#include "server/launch.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <jansson.h>

#include "server/hash.h"

extern char **environ;

int gb_launcher_init(gb_launcher *l, const char *cmd, size_t min_units, const char *db,
		     char *err, size_t errsize)
{
	char cwd[PATH_MAX];
	ssize_t n;

	memset(l, 0, sizeof *l);
	if (cmd == NULL || cmd[0] == '\0')
		return 0;
	snprintf(l->cmd, sizeof l->cmd, "%s", cmd);
	l->min_units = min_units;
	n = readlink("/proc/self/exe", l->self, sizeof l->self - 1);
	if (n <= 0) {
		snprintf(err, errsize, "launcher: cannot find this program (/proc/self/exe)");
		return -1;
	}
	l->self[n] = '\0';
	if (db[0] == '/') {
		snprintf(l->db, sizeof l->db, "%s", db);
	} else if (getcwd(cwd, sizeof cwd) != NULL &&
		   (size_t)snprintf(l->db, sizeof l->db, "%s/%s", cwd, db) < sizeof l->db) {
		/* the launched run may start elsewhere (a batch system's directory) */
	} else {
		snprintf(err, errsize, "launcher: cannot make the store's path absolute");
		return -1;
	}
	return 0;
}

int gb_launcher_wants(const gb_launcher *l, const gb_job *job)
{
	return l != NULL && l->cmd[0] != '\0' && gb_job_nunits(job) >= l->min_units;
}

/* A temporary file "<TMPDIR>/gimbal-<what>-XXXXXX": its fd, and its name in path. */
static int gb_launch_temp(const char *what, char *path, size_t size)
{
	const char *dir = getenv("TMPDIR");

	if (dir == NULL || dir[0] == '\0')
		dir = "/tmp";
	if ((size_t)snprintf(path, size, "%s/gimbal-%s-XXXXXX", dir, what) >= size)
		return -1;
	return mkstemp(path);
}

static int gb_launch_write_all(int fd, const char *s, size_t n)
{
	while (n > 0) {
		ssize_t w = write(fd, s, n);

		if (w < 0 && errno == EINTR)
			continue;
		if (w <= 0)
			return -1;
		s += w;
		n -= (size_t)w;
	}
	return 0;
}

/* The environment without OMPI_*, PMIX_*, PMI_* (a malloc'd array of borrowed strings). */
static char **gb_launch_env(void)
{
	size_t n = 0, k = 0, i;
	char **env;

	while (environ[n] != NULL)
		n++;
	env = calloc(n + 1, sizeof *env);
	if (env == NULL)
		return NULL;
	for (i = 0; i < n; i++)
		if (strncmp(environ[i], "OMPI_", 5) != 0 && strncmp(environ[i], "PMIX_", 5) != 0 &&
		    strncmp(environ[i], "PMI_", 4) != 0)
			env[k++] = environ[i];
	return env;
}

/* The launched run's stderr: its last problem line into prob, else its last line. */
static void gb_launch_problem(const char *errpath, int status, const char *cmd,
			      gb_problem *prob)
{
	FILE *f = fopen(errpath, "r");
	char line[2048], last[2048] = "", problem[2048] = "";
	json_t *doc = NULL;

	while (f != NULL && fgets(line, sizeof line, f) != NULL) {
		size_t n = strlen(line);

		while (n > 0 && (line[n - 1] == '\n' || line[n - 1] == '\r'))
			line[--n] = '\0';
		if (n == 0 || line[0] == '-')
			continue;      /* mpirun's banners */
		if (strncmp(line, "{\"type\"", 7) == 0)
			memcpy(problem, line, n + 1);
		memcpy(last, line, n + 1);
	}
	if (f != NULL)
		fclose(f);
	if (problem[0] != '\0')
		doc = json_loads(problem, 0, NULL);
	if (json_is_object(doc)) {
		const char *type = json_string_value(json_object_get(doc, "type"));
		const char *slug = type ? strrchr(type, '/') : NULL;
		json_int_t st = json_integer_value(json_object_get(doc, "status"));

		gb_problem_set(prob, st >= 400 && st < 600 ? (int)st : 500,
			       slug ? slug + 1 : "job-failed",
			       json_string_value(json_object_get(doc, "title")),
			       json_string_value(json_object_get(doc, "pointer")) ?
			       json_string_value(json_object_get(doc, "pointer")) : "",
			       "%s", json_string_value(json_object_get(doc, "detail")) ?
			       json_string_value(json_object_get(doc, "detail")) : "");
	} else if (WIFSIGNALED(status)) {
		gb_problem_set(prob, 500, "job-failed", NULL, "", "the launched run (%.200s) "
			       "ended by signal %d: %.200s", cmd, WTERMSIG(status), last);
	} else {
		gb_problem_set(prob, 500, "job-failed", NULL, "", "the launched run (%.200s) "
			       "exited with status %d: %.200s", cmd,
			       WIFEXITED(status) ? WEXITSTATUS(status) : -1, last);
	}
	json_decref(doc);
}

/* The records of a launched run seen so far: which units' values were listed. */
typedef struct gb_launch_seen {
	const gb_job *job;          /* borrowed */
	const gb_task_sink *sink;   /* where the values go */
	unsigned char *listed;      /* by unit: 1 once listed (or found unreadable) */
	size_t units;               /* of the job */
} gb_launch_seen;

/* gb_store_task_each: a record not listed yet, its hash holding: list its values. */
static int gb_launch_list_one(size_t task, const char *hash, const void *bytes, size_t len,
			      void *ctx)
{
	gb_launch_seen *sn = ctx;
	char h[GB_ID_LEN + 1];

	if (task >= sn->units || sn->listed[task] || gb_hash_bytes(bytes, len, h) != 0 ||
	    strcmp(h, hash) != 0)
		return 0;
	sn->listed[task] = 1;
	gb_job_unit_items(sn->job, task, bytes, len, sn->sink);
	return 0;
}

static void gb_launch_sleep_ms(long ms)
{
	struct timespec ts = { ms / 1000, (ms % 1000) * 1000000L };

	nanosleep(&ts, NULL);
}

gb_status gb_launch_run(const gb_launcher *l, const char *id, const gb_job *job,
			gb_store *store, gb_tasks_progress_fn progress, void *pctx,
			const gb_task_sink *sink, gb_problem *prob)
{
	gb_launch_seen seen = { job, sink, NULL, 0 };
	long long listed_at = 0;
	char specpath[PATH_MAX], errpath[PATH_MAX], script[1200];
	int specfd = -1, errfd = -1, status = 0, stopped = 0, i;
	size_t units = gb_job_nunits(job);
	char **env = NULL;
	double frac = 0;
	gb_status rc = GB_EINTERNAL;
	pid_t pid = -1;
	long tick = 0;

	specpath[0] = errpath[0] = '\0';
	if (sink != NULL && sink->item != NULL && gb_job_units_are_tasks(job)) {
		seen.units = units;
		seen.listed = calloc(units, 1);   /* NULL: the values are not listed */
	}
	specfd = gb_launch_temp("spec", specpath, sizeof specpath);
	errfd = gb_launch_temp("launch", errpath, sizeof errpath);
	env = gb_launch_env();
	if (specfd < 0 || errfd < 0 || env == NULL ||
	    gb_launch_write_all(specfd, gb_job_canonical(job), gb_job_canonical_len(job)) ||
	    (size_t)snprintf(script, sizeof script, "exec %s \"$@\"", l->cmd) >=
	    sizeof script) {
		gb_problem_set(prob, 500, "job-failed", NULL, "", "cannot prepare the launched "
			       "run: %s", strerror(errno));
		goto out;
	}
	close(specfd);
	specfd = -1;
	pid = fork();
	if (pid < 0) {
		gb_problem_set(prob, 500, "job-failed", NULL, "", "cannot start the launcher: %s",
			       strerror(errno));
		goto out;
	}
	if (pid == 0) {
		/* the child: only async-signal-safe calls until exec */
		struct sigaction sa;
		sigset_t none;
		int nul = open("/dev/null", O_RDWR);

		setpgid(0, 0);
		memset(&sa, 0, sizeof sa);
		sa.sa_handler = SIG_DFL;
		sigaction(SIGPIPE, &sa, NULL);
		sigaction(SIGINT, &sa, NULL);
		sigaction(SIGTERM, &sa, NULL);
		sigemptyset(&none);
		sigprocmask(SIG_SETMASK, &none, NULL);
		if (nul >= 0) {
			dup2(nul, 0);
			dup2(nul, 1);
		}
		dup2(errfd, 2);
		execve("/bin/sh", (char *const[]){ "sh", "-c", script, "sh", (char *)l->self,
			"run", "--mpi", "--db", (char *)l->db, specpath, NULL }, env);
		_exit(127);
	}
	setpgid(pid, pid);   /* either side may win the race; both ask the same */
	for (;;) {
		pid_t w = waitpid(pid, &status, WNOHANG);

		if (w == pid || (w < 0 && errno != EINTR))
			break;
		if (tick % 10 == 0 && units > 0 && !stopped) {
			long long n = 0;

			if (gb_store_task_count(store, id, &n) == GB_STORE_OK)
				frac = (double)n / (double)units;
			if (frac > 0.99)
				frac = 0.99;
			/* new records: their finished values, for /partial */
			if (seen.listed != NULL && n > listed_at &&
			    gb_store_task_each(store, id, gb_launch_list_one, &seen) == GB_STORE_OK)
				listed_at = n;
		}
		if (!stopped && progress != NULL && progress(frac, pctx)) {
			stopped = 1;
			kill(-pid, SIGTERM);
			for (i = 0; i < 100 && waitpid(pid, &status, WNOHANG) == 0; i++)
				gb_launch_sleep_ms(50);
			if (i == 100) {
				kill(-pid, SIGKILL);
				waitpid(pid, &status, 0);
			}
			break;
		}
		tick++;
		gb_launch_sleep_ms(50);
	}
	/* what is left of the process group (ranks still cleaning up) gets 5 s */
	for (i = 0; i < 100 && kill(-pid, 0) == 0; i++)
		gb_launch_sleep_ms(50);
	if (i == 100)
		kill(-pid, SIGKILL);
	if (stopped) {
		gb_problem_set(prob, 409, "cancelled", NULL, "", "the job was stopped");
		rc = GB_ECANCELED;
	} else if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
		rc = GB_OK;
	} else {
		gb_launch_problem(errpath, status, l->cmd, prob);
		rc = GB_EINVAL;
	}
out:
	if (specfd >= 0)
		close(specfd);
	if (errfd >= 0)
		close(errfd);
	if (specpath[0] != '\0')
		unlink(specpath);
	if (errpath[0] != '\0')
		unlink(errpath);
	free(env);
	free(seen.listed);
	return rc;
}
