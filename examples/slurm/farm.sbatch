#!/usr/bin/env bash
# A task file as a SLURM job: wq-farm (docs/FARM.md), one rank per node and one slot per core, so
# a node's tasks share one MPI process and the node's cores. Submit from the checkout's top folder:
#
#   sbatch examples/slurm/farm.sbatch tasks.txt --joblog farm.log
#   sbatch examples/slurm/farm.sbatch tasks.txt --joblog farm.log --resume    # after the time limit
#   sbatch --nodes=16 examples/slurm/farm.sbatch --template './simulate {}' inputs.txt --joblog farm.log
#
# At the time limit SLURM sends SIGTERM to every rank: wq-farm kills its running tasks' process groups,
# its joblog already holds every finished task, and the job exits 143; the same command with --resume
# runs only what is left (and any task whose line was edited since). Tasks with OpenMP threads of their
# own: raise --cpus-per-task's share per task with WQ_SLOTS (each task gets OMP_NUM_THREADS = the
# rank's CPUs / slots and, under srun's --cpu-bind=cores, that many cores of its own).
# Without SLURM, `bash examples/slurm/farm.sbatch ...` runs the same on this machine (WQ_RANKS ranks
# of WQ_SLOTS slots, default 2 x 1).
#SBATCH --job-name=wq-farm
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=32
#SBATCH --time=01:00:00
#SBATCH --output=wq-farm-%j.out
set -euo pipefail

root=${SLURM_SUBMIT_DIR:-$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)}
program=${WQ_PROGRAM:-$root/build/tools/wq-farm/wq-farm}
[[ -x $program ]] || { echo "farm.sbatch: no $program: build first (scripts/build), or set WQ_PROGRAM" >&2; exit 2; }
# One slot per CPU of the rank unless WQ_SLOTS says otherwise.
slots=${WQ_SLOTS:-${SLURM_CPUS_PER_TASK:-${WQ_THREADS:-1}}}
[[ $slots =~ ^[1-9][0-9]*$ ]] || { echo "farm.sbatch: WQ_SLOTS must be a positive integer, not '$slots'" >&2; exit 2; }
exec "$root/examples/slurm/wq-run" "$program" --slots "$slots" "$@"
