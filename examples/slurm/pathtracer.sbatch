#!/usr/bin/env bash
# The path tracer on a SLURM cluster: 2 nodes x 4 ranks x 8 OpenMP threads below; change the
# #SBATCH lines (or override them on sbatch's command line) for your nodes. Submit from the
# checkout's top folder, after building it there (scripts/build), with the path tracer's options:
#
#   sbatch examples/slurm/pathtracer.sbatch --width 1920 --height 1080 --spp 1024 --strategy work_stealing --output big.png
#   WQ_LAUNCHER=mpirun sbatch examples/slurm/pathtracer.sbatch ...    # Open MPI's mpirun, not srun
#   WQ_SRUN_MPI=pmix sbatch examples/slurm/pathtracer.sbatch ...      # srun --mpi=pmix
#
#   WQ_RESTARTS=2 sbatch examples/slurm/pathtracer.sbatch --checkpoint big.ckpt --output big.png ...
#       # a rank killed (kill -9, the OOM killer, a crash): the render continues from big.ckpt with
#       # --resume, twice at most (wq-run --restarts; give --time room for the restarts)
#
# Without SLURM, `bash examples/slurm/pathtracer.sbatch ...` runs the same on this machine
# (WQ_RANKS ranks of WQ_THREADS threads; 2 and 1 by default). Only rank 0 writes the image.
#SBATCH --job-name=pathtracer
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=4
#SBATCH --cpus-per-task=8
#SBATCH --time=00:30:00
#SBATCH --output=pathtracer-%j.out
set -euo pipefail

# sbatch runs a copy of this script from its spool folder: find the checkout from where it was submitted.
root=${SLURM_SUBMIT_DIR:-$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)}
program=${WQ_PATHTRACER:-$root/build/pathtracer/pathtracer}
[[ -x $program ]] || { echo "pathtracer.sbatch: no $program: build first (scripts/build), or set WQ_PATHTRACER" >&2; exit 2; }
# --threads comes from --cpus-per-task: do not give it again. The progress line goes to the job's
# output file every 2 s (no terminal there, so no bar).
restarts=()
[[ -n ${WQ_RESTARTS:-} ]] && restarts=(--restarts "$WQ_RESTARTS")
exec "$root/examples/slurm/wq-run" --threads-flag --threads ${restarts[@]+"${restarts[@]}"} "$program" "$@"
