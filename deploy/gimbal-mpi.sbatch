#!/usr/bin/env bash
# Slurm batch script for one gimbal job over MPI ranks (deploy/launch-slurm.sh submits
# it; by hand: sbatch deploy/gimbal-mpi.sbatch /path/to/gimbal run --mpi --db DB SPEC).
# The arguments are the gimbal command line; srun starts one rank per task, rank 0 hands
# out the units and writes the store. One rank a node, its compute threads on the node's
# cores (a rank's default thread count is the cores its affinity gives it, here
# --cpus-per-task): a basin job's grid is then held once a node, not once a core (about
# 66 bytes a cell a rank, README "Memory of a rank"). Adjust the resources to the site.
#SBATCH --job-name=gimbal
#SBATCH --nodes=4
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=32
#SBATCH --time=04:00:00
#SBATCH --output=gimbal-%j.log
set -euo pipefail
# Open MPI through Slurm's PMIx (Debian's Open MPI 4 has it); `mpirun "$@"` also works
# inside an allocation.
exec srun --mpi=pmix "$@"
