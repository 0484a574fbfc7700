/*
 * cmd.h: the subcommands of the gimbal program. Each takes the arguments after its name
 * and returns the process exit status: 0 success, 1 failure at run time, 2 bad usage or
 * (for run) a spec the api rejects.
 */
#ifndef GB_CMD_H
#define GB_CMD_H

/* gimbal serve [flags]: the daemon, until SIGINT or SIGTERM. */
int gb_serve_main(int argc, char **argv);
/* gimbal run SPEC.json|- [--db PATH] [--no-cache] [--workers N]: one job (its tasks on N
 * threads), result bytes on stdout. */
int gb_run_main(int argc, char **argv);
/* gimbal run --mpi ... (under mpirun): one job's units over the MPI ranks
 * (server/mpirun.c); without MPI at build time, a message and 2. */
int gb_mpi_main(int argc, char **argv);
/* 1 when this build has MPI. */
int gb_mpi_available(void);

#endif
