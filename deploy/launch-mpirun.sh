#!/usr/bin/env bash
# A launcher for `gimbal serve --launcher deploy/launch-mpirun.sh`: runs a big job's
# units over the hosts of a hostfile with Open MPI, rank 0 on this machine (where the
# daemon's store is). The daemon calls it as
#     deploy/launch-mpirun.sh GIMBAL run --mpi --db DB SPECFILE
# and tracks it as an ordinary job: progress from the units rank 0 records in the store,
# DELETE sends SIGTERM to this process group, the result is read from the store.
#   GIMBAL_HOSTFILE  Open MPI hostfile (default: ~/.gimbal-hosts); the same gimbal binary
#                    must be at the same path on every host
#   GIMBAL_NP        ranks (default: 64)
set -euo pipefail
hostfile=${GIMBAL_HOSTFILE:-$HOME/.gimbal-hosts}
np=${GIMBAL_NP:-64}
# rank 0 first on this host: --map-by node with this host listed first in the file
# odls_base_sigkill_timeout: 10 s from mpirun's SIGTERM (a lost rank, a cancel) to its
# SIGKILL (Open MPI's default: 1 s), time for rank 0 to write the failed row
exec mpirun --hostfile "$hostfile" -np "$np" --map-by node \
	--mca odls_base_sigkill_timeout 10 "$@"
