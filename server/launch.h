/*
 * launch.h: big jobs handed to a launcher (`gimbal serve --launcher CMD`), e.g. an
 * `mpirun --hostfile H -np 64` or an sbatch wrapper (deploy/launch-slurm.sh).
 *
 * A claimed job of at least min_units units (api.h gb_job_nunits) is published in the
 * scheduler as one task, which runs
 *     /bin/sh -c 'exec CMD "$@"' sh GIMBAL run --mpi --db DB SPECFILE
 * (GIMBAL this program, DB the daemon's store, SPECFILE the job's canonical spec in a
 * temporary file) in a process group of its own, with the inherited OMPI_*, PMIX_* and
 * PMI_* variables removed (a nested mpirun must not join the daemon's own MPI job, if
 * any), stdout discarded and stderr kept for the problem. The job stays an ordinary job:
 * its status is the store row the daemon claimed; its progress is the launched run's
 * recorded units (the store's tasks table, server/mpirun.c) over its units, read every
 * 0.5 s; a cancel or a shutdown sends SIGTERM to the process group (SIGKILL after 5 s; after
 * the launcher's exit what is left of its group gets 5 s more before SIGKILL),
 * which the launched run answers by stopping at once (its recorded units stay, so the
 * job, queued again by a shutdown, resumes where it was). On exit 0 the launched run has
 * stored the result as done in the same store; the daemon reads it from there. A non-zero
 * exit fails the job with the launched run's problem (its last JSON problem line on
 * stderr) or, without one, the exit status and the last line of its stderr.
 */
#ifndef GB_LAUNCH_H
#define GB_LAUNCH_H

#include <stddef.h>

#include "api/api.h"
#include "server/store.h"
#include "server/tasks.h"

typedef struct gb_launcher {
	char cmd[1024];        /* the launcher, sh syntax; "" for none */
	size_t min_units;      /* units from which a job is launched */
	char self[4096];       /* this program (/proc/self/exe) */
	char db[4096];         /* the store, as an absolute path */
} gb_launcher;

/* Fill l (cmd "" leaves it off). 0, or -1 with a message. */
int gb_launcher_init(gb_launcher *l, const char *cmd, size_t min_units, const char *db,
		     char *err, size_t errsize);
/* 1 when job goes to the launcher. */
int gb_launcher_wants(const gb_launcher *l, const gb_job *job);
/*
 * Run job id through the launcher and wait, calling progress(fraction, pctx) every 50 ms
 * (non-zero: stop the launched run). The finished values of the units the launched run
 * records in the store (a job whose units are tasks) go to sink (may be NULL) as they
 * appear, each unit's once, checked against its hash (looked at every 0.5 s, when the
 * count of records grew). GB_OK: the result is in the store; GB_ECANCELED when stopped;
 * otherwise prob says why.
 */
gb_status gb_launch_run(const gb_launcher *l, const char *id, const gb_job *job,
			gb_store *store, gb_tasks_progress_fn progress, void *pctx,
			const gb_task_sink *sink, gb_problem *prob);

#endif
