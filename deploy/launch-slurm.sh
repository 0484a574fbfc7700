#!/usr/bin/env bash
# A launcher for `gimbal serve --launcher deploy/launch-slurm.sh`: submits a big job as
# a Slurm batch job (deploy/gimbal-mpi.sbatch) and waits for it (sbatch --wait), so the
# daemon tracks it as an ordinary job; a DELETE (SIGTERM to this script) cancels the
# Slurm job with scancel. Called as
#     deploy/launch-slurm.sh GIMBAL run --mpi --db DB SPECFILE
# Rank 0 runs on the allocation's first node and opens DB there: the store and the spec
# file must be on a file system that node shares with the daemon (with working POSIX
# locks for SQLite; NFS often has not: prefer deploy/launch-mpirun.sh from the daemon's
# host when in doubt). The spec file is copied next to the store first, since the
# daemon's temporary directory is usually local.
#   GIMBAL_SBATCH_ARGS  extra sbatch options (e.g. "--partition=short --nodes=4")
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
[ $# -ge 6 ] || { echo "usage: $0 GIMBAL run --mpi --db DB SPECFILE" >&2; exit 2; }
db=$5
spec=$6
shared="$(dirname "$db")/gimbal-spec-$$.json"
cp "$spec" "$shared"
jobid=""
# shellcheck disable=SC2317  # called by the trap
cleanup() {
  if [ -n "$jobid" ]; then scancel "$jobid" 2>/dev/null || true; fi
  rm -f "$shared"
}
trap 'cleanup; exit 143' TERM INT
trap 'rm -f "$shared"' EXIT
# shellcheck disable=SC2086  # GIMBAL_SBATCH_ARGS is a list of options
jobid=$(sbatch --parsable ${GIMBAL_SBATCH_ARGS:-} "$here/gimbal-mpi.sbatch" \
        "$1" "$2" "$3" "$4" "$db" "$shared")
jobid=${jobid%%;*}
echo "gimbal launch-slurm: Slurm job $jobid" >&2
# wait for the job to end (sbatch --wait cannot be interrupted cleanly by a trap)
while state=$(squeue -h -j "$jobid" -o %T 2>/dev/null) && [ -n "$state" ]; do
  sleep 5 & wait $!
done
rc=$(sacct -n -X -j "$jobid" -o ExitCode 2>/dev/null | head -1 | tr -d ' ' | cut -d: -f1)
exit "${rc:-1}"
