#!/usr/bin/env bash
# A libwq user program on a SLURM cluster: wq_sweep (examples/sweep), one rank per core, as a program
# without threads of its own runs best. Submit from the checkout's top folder after building it:
#
#   sbatch examples/slurm/sweep.sbatch --points 1000000 --output lyapunov.csv
#   sbatch --nodes=8 examples/slurm/sweep.sbatch --strategy adaptive --points 10000000
#
# Your own program: copy this file and change `program`; libwq needs nothing of the job but MPI.
# Without SLURM, `bash examples/slurm/sweep.sbatch ...` runs the same on this machine (WQ_RANKS ranks).
#SBATCH --job-name=wq-sweep
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=32
#SBATCH --cpus-per-task=1
#SBATCH --time=00:10:00
#SBATCH --output=wq-sweep-%j.out
set -euo pipefail

root=${SLURM_SUBMIT_DIR:-$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)}
program=${WQ_PROGRAM:-$root/build/examples/wq_sweep}
[[ -x $program ]] || { echo "sweep.sbatch: no $program: build first (scripts/build), or set WQ_PROGRAM" >&2; exit 2; }
exec "$root/examples/slurm/wq-run" "$program" "$@"
