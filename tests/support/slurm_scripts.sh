#!/usr/bin/env bash
# The SLURM job scripts of examples/slurm, run here without a cluster:
#  1. outside SLURM, pathtracer.sbatch renders on 2 local ranks with the serial run's checksum, and
#     sweep.sbatch's wq_sweep passes its own --check;
#  2. inside a faked SLURM job (SLURM_JOB_ID, SLURM_NTASKS=3, SLURM_CPUS_PER_TASK=1, and an `srun` on
#     PATH that records its arguments and starts the program on 3 local ranks with mpirun), both
#     scripts call srun with --ntasks=3 --cpus-per-task=1 --cpu-bind=cores (and --mpi=pmix when
#     WQ_SRUN_MPI=pmix), give the path tracer --threads 1, and again get the serial checksum.
#
#   slurm_scripts.sh SOURCE_DIR BUILD_DIR MPIEXEC [MPIEXEC_FLAGS...]
set -uo pipefail

source_dir=$1 build_dir=$2 mpiexec=$3
shift 3
mpiexec_flags=("$@")

fail() {
    echo "slurm_scripts: $*" >&2
    exit 1
}

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
pathtracer=$build_dir/pathtracer/pathtracer
sweep=$build_dir/examples/wq_sweep
size=(--width 40 --height 30 --spp 4 --checksum --quiet)
serial=$("$pathtracer" --strategy serial "${size[@]}") || fail "the serial render failed"
echo "serial: $serial"

# 1. Outside SLURM (nothing of SLURM's in the environment).
unset SLURM_JOB_ID SLURM_NTASKS SLURM_CPUS_PER_TASK SLURM_SUBMIT_DIR
out=$(WQ_PATHTRACER=$pathtracer WQ_RANKS=2 bash "$source_dir/examples/slurm/pathtracer.sbatch" "${size[@]}" --strategy adaptive 2>"$work/err") ||
    { cat "$work/err"; fail "pathtracer.sbatch failed outside SLURM"; }
[[ $out == "$serial" ]] || fail "pathtracer.sbatch on 2 local ranks printed '$out', the serial run '$serial'"
grep -q "mpirun -np 2 " "$work/err" || { cat "$work/err"; fail "outside SLURM the script did not use mpirun -np 2"; }
WQ_PROGRAM=$sweep WQ_RANKS=2 bash "$source_dir/examples/slurm/sweep.sbatch" --points 300 --check >"$work/out" 2>&1 ||
    { cat "$work/out"; fail "sweep.sbatch --check failed outside SLURM"; }

# 2. In a faked job: srun records its arguments and runs the program on SLURM_NTASKS local ranks.
mkdir -p "$work/bin"
cat >"$work/bin/srun" <<STUB
#!/usr/bin/env bash
echo "\$*" >>"$work/srun.log"
while [[ \$1 == --* ]]; do shift; done
exec "$mpiexec" -n "\$SLURM_NTASKS" ${mpiexec_flags[*]} -x OMP_NUM_THREADS "\$@"
STUB
chmod +x "$work/bin/srun"
export SLURM_JOB_ID=4242 SLURM_NTASKS=3 SLURM_CPUS_PER_TASK=1 SLURM_SUBMIT_DIR=$source_dir
out=$(PATH=$work/bin:$PATH WQ_PATHTRACER=$pathtracer WQ_SRUN_MPI=pmix bash "$source_dir/examples/slurm/pathtracer.sbatch" \
    "${size[@]}" --strategy work_stealing 2>"$work/err") || { cat "$work/err"; fail "pathtracer.sbatch failed in a faked job"; }
[[ $out == "$serial" ]] || fail "pathtracer.sbatch under srun printed '$out', the serial run '$serial'"
PATH=$work/bin:$PATH WQ_PROGRAM=$sweep bash "$source_dir/examples/slurm/sweep.sbatch" --points 300 --check >"$work/out" 2>&1 ||
    { cat "$work/out"; fail "sweep.sbatch --check failed in a faked job"; }
cat "$work/srun.log"
head -1 "$work/srun.log" | grep -q -- "--ntasks=3 --cpus-per-task=1 --cpu-bind=cores --mpi=pmix .*pathtracer --threads 1 " ||
    fail "srun was not called as expected for the path tracer"
sed -n 2p "$work/srun.log" | grep -q -- "--ntasks=3 --cpus-per-task=1 --cpu-bind=cores .*wq_sweep --points 300 --check" ||
    fail "srun was not called as expected for wq_sweep"
echo "slurm_scripts: both scripts ran outside SLURM and under a faked srun with the expected results"
