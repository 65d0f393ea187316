#!/usr/bin/env bash
# examples/slurm/wq-run --restarts N, in three parts (the first argument picks one):
#  usage    bad --restarts values, a missing checkpoint and wq-run's other bad options: exit status 2,
#           one line on stderr, and the program never started (also under a faked SLURM job);
#           --help; srun gets --kill-on-bad-exit=1 with restarts only.
#  failing  stand-in programs under mpirun: a job killed every time stops after N restarts with the
#           last status, resuming from the second attempt on; bad usage (2) and --no-restart-on
#           statuses are not retried; a job that failed before writing its checkpoint starts again
#           without --resume; a process of the ended job still holding the checkpoint is waited
#           for; SIGTERM to wq-run stops the job without a restart.
#  kill     the path tracer on 2 ranks: kill -9 of rank 1 at about 40 % of the render (by the
#           checkpoint's size) under wq-run --restarts 1 ends in the serial checksum, and the
#           restarted run rendered only the rows the checkpoint lacked; the same with rank 0 killed
#           under a faked srun, through pathtracer.sbatch with WQ_RESTARTS=1, and of rank 1 in the
#           faked job with WQ_LAUNCHER=mpirun.
# Every process killed here is one of this test's jobs, found from the pids it started.
#
#   wq_run_restarts.sh usage|failing|kill SOURCE_DIR BUILD_DIR MPIEXEC [MPIEXEC_FLAGS...]
set -uo pipefail

part=$1 source_dir=$2 build_dir=$3 mpiexec=$4
shift 4
mpiexec_flags=("$@")
wq_run=$source_dir/examples/slurm/wq-run

fail() {
    echo "wq_run_restarts ($part): $*" >&2
    exit 1
}

# The pids under a process, depth first, the process itself included.
descendants() {
    local child
    echo "$1"
    for child in $(pgrep -P "$1"); do
        descendants "$child"
    done
}

# Kills what is left of the jobs this test started in the background (their pids are in `started`).
started=()
kill_started() {
    local pid
    for pid in "${started[@]}"; do
        for p in $(descendants "$pid" 2>/dev/null); do kill -KILL "$p" 2>/dev/null; done
    done
}

work=$(mktemp -d)
trap 'kill_started; rm -rf "$work"' EXIT
unset SLURM_JOB_ID SLURM_NTASKS SLURM_CPUS_PER_TASK SLURM_SUBMIT_DIR WQ_LAUNCHER WQ_DRY_RUN
export WQ_RANKS=2 WQ_THREADS=1

# A faked SLURM job: an `srun` on PATH that records its arguments and runs the program on
# SLURM_NTASKS local ranks with mpirun.
fake_slurm() {
    mkdir -p "$work/bin"
    cat >"$work/bin/srun" <<STUB
#!/usr/bin/env bash
echo "\$*" >>"$work/srun.log"
while [[ \$1 == --* ]]; do shift; done
exec "$mpiexec" -n "\$SLURM_NTASKS" ${mpiexec_flags[*]} -x OMP_NUM_THREADS "\$@"
STUB
    chmod +x "$work/bin/srun"
}

# ---- usage -------------------------------------------------------------------------------------------
# wq-run ARGS... must exit 2 with one line on stderr containing `expected`, before running anything.
refused() {
    local expected=$1
    shift
    rm -f "$work/ran"
    "$wq_run" "$@" >"$work/out" 2>"$work/err"
    local status=$?
    [[ $status == 2 ]] || { cat "$work/err"; fail "wq-run $* ended with status $status, not 2"; }
    [[ $(wc -l <"$work/err") == 1 ]] || { cat "$work/err"; fail "wq-run $* printed more or less than one line"; }
    grep -qF -- "$expected" "$work/err" || { cat "$work/err"; fail "wq-run $*: no '$expected' in its error"; }
    [[ ! -e $work/ran ]] || fail "wq-run $* started the program although it refused to"
    [[ ! -s $work/out ]] || fail "wq-run $* printed on stdout"
}

usage_part() {
    local program=$work/program
    printf '#!/usr/bin/env bash\ntouch "%s/ran"\n' "$work" >"$program"
    chmod +x "$program"
    for bad in abc -1 1.5 "" 1001 +1 01 " 1"; do
        refused "--restarts must be a whole number from 0 to 1000, not '$bad'" --restarts "$bad" "$program" --checkpoint c
        refused "not '$bad'" --restarts="$bad" "$program" --checkpoint c
    done
    refused "--restarts needs a value" --restarts
    # The missing checkpoint: the sentence names what is missing and how to give it.
    refused "--restarts needs a checkpoint to continue from: give the program --checkpoint FILE" \
        --restarts 2 "$program" --width 8 --resume
    refused "give the program --checkpoint FILE" --restarts 1 "$program" --checkpoint
    refused "give the program --journal FILE" --restarts 1 --checkpoint-flag --journal "$program" --checkpoint c
    refused "only apply with --restarts" --resume-flag --continue "$program" --checkpoint c
    refused "only apply with --restarts" --restarts 0 --no-restart-on 3 "$program"
    for bad in 0 256 a 1,,3 ""; do
        refused "--no-restart-on" --restarts 1 --no-restart-on "$bad" "$program" --checkpoint c
    done
    refused "must be a flag of the program" --restarts 1 --checkpoint-flag journal "$program" --journal c
    refused "unknown option '--restart'" --restart 1 "$program" --checkpoint c
    refused "there is no such program" --restarts 1 "$work/no-such-program" --checkpoint c
    # Under SLURM too, before srun is called.
    fake_slurm
    SLURM_JOB_ID=4242 SLURM_NTASKS=2 PATH=$work/bin:$PATH refused "needs a checkpoint" --restarts 1 "$program"
    [[ ! -e $work/srun.log ]] || fail "srun was called although wq-run refused"

    "$wq_run" --help >"$work/out" 2>&1 || fail "wq-run --help failed"
    for word in "--restarts N" "--checkpoint FILE" "--resume" "path" "--resume-flag" "--checkpoint-flag" \
        "--no-restart-on" "137" "--kill-on-bad-exit=1"; do
        grep -qF -- "$word" "$work/out" || fail "wq-run --help does not mention $word"
    done
    # --restarts 0 is no restart: no checkpoint needed. Restarts under srun add --kill-on-bad-exit=1.
    WQ_DRY_RUN=1 "$wq_run" --restarts 0 "$program" >/dev/null 2>"$work/err" || fail "--restarts 0 was refused"
    SLURM_JOB_ID=4242 SLURM_NTASKS=2 WQ_DRY_RUN=1 "$wq_run" --restarts 3 "$program" --checkpoint=c >/dev/null 2>"$work/err" ||
        { cat "$work/err"; fail "a dry run with restarts under SLURM failed"; }
    grep -q -- "^wq-run: srun --ntasks=2 .*--kill-on-bad-exit=1 $program --checkpoint=c$" "$work/err" ||
        { cat "$work/err"; fail "srun was not given --kill-on-bad-exit=1 with restarts"; }
    SLURM_JOB_ID=4242 SLURM_NTASKS=2 WQ_DRY_RUN=1 "$wq_run" "$program" >/dev/null 2>"$work/err"
    ! grep -q -- "--kill-on-bad-exit" "$work/err" || fail "srun was given --kill-on-bad-exit without restarts"
    [[ ! -e $work/ran ]] || fail "a dry run started the program"
    echo "wq_run_restarts: every bad option was refused with status 2 and one line, before anything ran"
}

# ---- failing -----------------------------------------------------------------------------------------
# A stand-in for a libwq program, run on 2 ranks by mpirun, that does what MODE says; each rank logs
# "attempt-args" on its line of $work/log. Rank 0 writes the checkpoint (given as --checkpoint FILE).
write_stub() {
    cat >"$work/stub" <<'STUB'
#!/usr/bin/env bash
checkpoint=
for ((i = 1; i <= $#; i++)); do [[ ${!i} == --checkpoint ]] && j=$((i + 1)) && checkpoint=${!j}; done
rank=$OMPI_COMM_WORLD_RANK
echo "$rank $*" >>"$STUB_LOG"
attempt=$(grep -c "^$rank " "$STUB_LOG")  # this rank's own lines: the ranks do not wait for each other
# Any process of an earlier attempt that still has the checkpoint open is an overlap.
[[ $rank == 0 && -n $(find /proc/[0-9]*/fd -maxdepth 1 -lname "$(realpath -m "$checkpoint")" 2>/dev/null) ]] &&
    echo overlap >>"$STUB_LOG"
case $STUB_MODE in
    killed)  # rank 0 writes to the checkpoint, rank 1 is killed every time
        [[ $rank == 0 ]] && { echo row >>"$checkpoint"; exec sleep 20; }
        sleep 0.2; kill -KILL $$ ;;
    usage) exit 2 ;;
    status5) [[ $rank == 1 ]] && exit 5; exec sleep 20 ;;
    once)  # the first attempt fails (status 1) before the checkpoint holds anything, the second succeeds
        ((attempt > 1)) && exit 0
        [[ $rank == 1 ]] && exit 1; exec sleep 20 ;;
    wrote)  # the first attempt fails (status 1) after rank 0 wrote to the checkpoint, the second succeeds
        ((attempt > 1)) && exit 0
        [[ $rank == 0 ]] && { echo row >>"$checkpoint"; exec sleep 20; }
        sleep 0.2; exit 1 ;;
    holder)  # the first attempt's rank 0 leaves a process that holds the checkpoint for 1 s
        ((attempt > 1)) && exit 0
        if [[ $rank == 0 ]]; then
            echo row >>"$checkpoint"
            setsid bash -c 'exec 3>>"$1"; sleep 1' holder "$checkpoint" </dev/null >/dev/null 2>&1 &
            echo "holder $!" >>"$STUB_LOG"
            exec sleep 20
        fi
        sleep 0.3; exit 1 ;;
    sleeper) exec sleep 30 ;;
esac
STUB
    chmod +x "$work/stub"
}

# Runs the stub under wq-run ARGS... with STUB_MODE=mode; sets `status`, `err` (wq-run's stderr) and
# `attempts` (how many times rank 0 started).
run_stub() {
    local mode=$1
    shift
    rm -f "$work/log" "$work/ckpt"
    STUB_MODE=$mode STUB_LOG=$work/log "$wq_run" "$@" >"$work/out" 2>"$work/err" &
    local pid=$!
    started+=("$pid")
    wait "$pid"
    status=$?
    err=$(cat "$work/err")
    attempts=$(grep -c "^0 " "$work/log" 2>/dev/null)
}

# The count of lines of wq-run's stderr that match a pattern.
lines() { grep -c -- "$1" <<<"$err"; }

failing_part() {
    write_stub
    # mpirun waits odls_base_sigkill_timeout (1 s) after its SIGTERM to the other ranks of a failed job
    # before it ends; the stand-ins die of the SIGTERM at once.
    export OMPI_MCA_odls_base_sigkill_timeout=0
    local ck=$work/ckpt
    # Killed every time: 1 + 2 attempts, the last status, resumed from the second attempt on.
    run_stub killed --restarts 2 "$work/stub" --checkpoint "$ck" --other x
    [[ $status == 137 && $attempts == 3 ]] ||
        { echo "$err"; fail "a job killed every time with --restarts 2: status $status after $attempts attempts, not 137 after 3"; }
    [[ $(lines "^wq-run: restart [12] of 2: the job ended after .* s with status 137 (signal 9, SIGKILL") == 2 ]] ||
        { echo "$err"; fail "not two restart lines naming status 137 and SIGKILL"; }
    [[ $(lines "^wq-run: giving up after 2 restart(s): the job failed 3 times, the last after .* with status 137") == 1 ]] ||
        { echo "$err"; fail "no line saying wq-run gave up"; }
    [[ $(grep -c "^0 --checkpoint $ck --other x$" "$work/log") == 1 &&
        $(grep -c "^0 --checkpoint $ck --other x --resume$" "$work/log") == 2 ]] ||
        { cat "$work/log"; fail "the first attempt was not run as given and the restarts with --resume"; }
    echo "wq_run_restarts: killed every time: 3 attempts, status 137, restarts with --resume"

    run_stub usage --restarts 3 "$work/stub" --checkpoint "$ck"
    [[ $status == 2 && $attempts == 1 && $(lines "not restarting: the job ended with status 2 (bad usage)") == 1 ]] ||
        { echo "$err"; fail "bad usage (status 2) was retried or misreported: status $status, $attempts attempts"; }
    run_stub status5 --restarts 3 --no-restart-on 4,5 "$work/stub" --checkpoint "$ck"
    [[ $status == 5 && $attempts == 1 && $(lines "status 5 (in --no-restart-on)") == 1 ]] ||
        { echo "$err"; fail "status 5 with --no-restart-on 4,5 was retried: status $status, $attempts attempts"; }
    run_stub status5 --restarts 1 "$work/stub" --checkpoint "$ck"
    [[ $status == 5 && $attempts == 2 ]] || { echo "$err"; fail "status 5 was not retried once: $attempts attempts"; }
    echo "wq_run_restarts: status 2 and --no-restart-on statuses not retried, others retried"

    # Failed before the checkpoint held anything: the restart starts again, without --resume.
    run_stub once --restarts 3 "$work/stub" --checkpoint "$ck"
    [[ $status == 0 && $attempts == 2 && $(lines "running it from the beginning: the checkpoint $ck holds nothing yet") == 1 &&
        $(lines "succeeded after 1 restart(s)") == 1 ]] || { echo "$err"; fail "a job that failed once did not succeed on its restart"; }
    ! grep -q -- --resume "$work/log" || { cat "$work/log"; fail "--resume was given although the checkpoint was empty"; }
    # --resume already among the program's arguments is not given twice.
    run_stub wrote --restarts 1 "$work/stub" --resume --checkpoint "$ck"
    [[ $(grep -c -- "--resume.*--resume" "$work/log") == 0 && $(lines "again (ARGS have --resume") == 1 ]] ||
        { cat "$work/log"; fail "--resume was given twice"; }
    # Named flags of another program.
    run_stub wrote --restarts 1 --checkpoint-flag --journal --resume-flag --continue "$work/stub" --journal="$ck" --checkpoint "$ck"
    [[ $(grep -c -- "^0 --journal=$ck --checkpoint $ck --continue$" "$work/log") == 1 ]] ||
        { cat "$work/log"; fail "--resume-flag --continue was not given on the restart"; }
    echo "wq_run_restarts: an empty checkpoint starts again; the resume flag is given once, by its name"

    # A process of the ended job still holds the checkpoint: the restart waits until it is closed.
    run_stub holder --restarts 1 "$work/stub" --checkpoint "$ck"
    holder=$(sed -n 's/^holder //p' "$work/log")
    [[ -n $holder ]] && started+=("$holder")
    [[ $status == 0 && $attempts == 2 ]] || { echo "$err"; fail "the holder job did not succeed on its restart"; }
    [[ $(lines "waiting for process(es) $holder of the ended job to close the checkpoint") == 1 ]] ||
        { echo "$err"; fail "wq-run did not wait for the checkpoint's holder $holder"; }
    ! grep -q overlap "$work/log" || { cat "$work/log"; fail "the restart began while the checkpoint was still open"; }
    echo "wq_run_restarts: the restart waited for the old job's process to close the checkpoint"

    # SIGTERM to wq-run: no restart, the job ends, wq-run with the job's status.
    rm -f "$work/log"
    STUB_MODE=sleeper STUB_LOG=$work/log "$wq_run" --restarts 5 "$work/stub" --checkpoint "$ck" >/dev/null 2>"$work/err" &
    local pid=$!
    started+=("$pid")
    for _ in $(seq 200); do
        [[ $(grep -c . "$work/log" 2>/dev/null) == 2 ]] && break
        sleep 0.05
    done
    kill -TERM "$pid"
    wait "$pid"
    status=$?
    err=$(cat "$work/err")
    [[ $status != 0 && $(lines "stopped by SIGTERM: the job ended with status $status.*; no restart") == 1 ]] ||
        { echo "$err"; fail "SIGTERM to wq-run: status $status"; }
    [[ $(grep -c "^0 " "$work/log") == 1 ]] || fail "the job was restarted after SIGTERM"
    echo "wq_run_restarts: SIGTERM stopped the job with status $status and no restart"
}

# ---- kill --------------------------------------------------------------------------------------------
kill_part() {
    local pathtracer=$build_dir/pathtracer/pathtracer height=32
    local size=(--width 48 --height "$height" --spp 4 --checksum --quiet)
    # --random-delay makes the render last (~1 s at 2 ranks); it is part of the checkpoint's identity.
    # Self-scheduling hands out one row at a time, so the checkpoint's records are single rows, and its
    # size says how many rows it holds (the default policy's first records are 7 rows each).
    local render=("${size[@]}" --random-delay 0.12 --checkpoint-interval 0.05 --strategy master_worker --chunk ss)
    serial=$("$pathtracer" --strategy serial "${size[@]}") || fail "the serial render failed"
    echo "serial: $serial"

    # Undisturbed: no restart, the serial checksum, and the whole checkpoint's size.
    out=$("$wq_run" --restarts 1 "$pathtracer" "${render[@]}" --checkpoint "$work/whole.ckpt" 2>"$work/err") ||
        { cat "$work/err"; fail "the undisturbed render failed"; }
    [[ $out == "$serial" ]] || fail "the undisturbed render printed '$out', the serial run '$serial'"
    ! grep -q "^wq-run: restart" "$work/err" || { cat "$work/err"; fail "an undisturbed job was restarted"; }
    whole=$(stat -c %s "$work/whole.ckpt")

    # kill -9 of RANK once the checkpoint has 40 % of the whole's bytes, under COMMAND (which ends in
    # wq-run --restarts 1 and the path tracer, or pathtracer.sbatch), given the render's options.
    killed_render() {
        local rank=$1 name=$2
        shift 2
        local ck=$work/$name.ckpt stats=$work/$name.json
        "$@" "${render[@]}" --checkpoint "$ck" --stats "$stats" >"$work/out" 2>"$work/err" &
        local pid=$! victim='' grown=0
        started+=("$pid")
        # The victim first (looking through the job's processes takes a while on a busy machine), then
        # the kill as soon as the checkpoint has grown enough.
        for _ in $(seq 400); do
            for p in $(descendants "$pid"); do
                tr '\0' '\n' <"/proc/$p/environ" 2>/dev/null | grep -qx "OMPI_COMM_WORLD_RANK=$rank" && victim=$p && break
            done
            [[ -n $victim ]] && break
            kill -0 "$pid" 2>/dev/null || break
            sleep 0.02
        done
        [[ -n $victim ]] || { cat "$work/err"; fail "$name: rank $rank was never found"; }
        for _ in $(seq 2000); do
            grown=$(stat -c %s "$ck" 2>/dev/null || echo 0)
            ((grown * 10 >= whole * 4)) && break
            kill -0 "$victim" 2>/dev/null || break
            sleep 0.005
        done
        kill -KILL "$victim" 2>/dev/null || { cat "$work/err"; fail "$name: rank $rank ended before it was killed"; }
        local at_kill
        at_kill=$(stat -c %s "$ck")
        wait "$pid" || { cat "$work/err"; fail "$name: wq-run --restarts 1 failed after rank $rank was killed"; }
        [[ $(cat "$work/out") == "$serial" ]] || fail "$name: the restarted render printed '$(cat "$work/out")', the serial run '$serial'"
        grep -q "^wq-run: restart 1 of 1: the job ended after .* s with status 137 (signal 9, SIGKILL: a rank or the launcher was killed); running it again with --resume" "$work/err" ||
            { cat "$work/err"; fail "$name: no restart line naming status 137"; }
        read -r replayed rendered < <(/usr/bin/python3 -c '
import json, sys
ranks = json.load(open(sys.argv[1]))
print(ranks[0]["replayed_items"], sum(r["items"] - r.get("duplicate_items", 0) for r in ranks))' "$stats")
        # The checkpoint had 40 % of its bytes, so about 40 % of the rows, when the rank was killed
        # (a record may be torn by the kill, and the header counts too: 2 rows of slack): the
        # restart took them and rendered only the rest.
        ((replayed + rendered == height && replayed >= height * 4 / 10 - 2)) ||
            fail "$name: the restart replayed $replayed rows and rendered $rendered (of $height; $grown of $whole bytes at the kill)"
        echo "wq_run_restarts: $name: rank $rank killed at $at_kill of $whole bytes; the restart replayed $replayed rows, rendered $rendered; serial checksum"
    }
    killed_render 1 mpirun "$wq_run" --restarts 1 "$pathtracer"
    # In a faked SLURM job, through the job script: WQ_RESTARTS=1 is its --restarts 1.
    fake_slurm
    killed_render 0 srun env SLURM_JOB_ID=4242 SLURM_NTASKS=2 SLURM_CPUS_PER_TASK=1 SLURM_SUBMIT_DIR="$source_dir" \
        PATH="$work/bin:$PATH" WQ_PATHTRACER="$pathtracer" WQ_RESTARTS=1 bash "$source_dir/examples/slurm/pathtracer.sbatch"
    [[ $(grep -c -- "--kill-on-bad-exit=1 .*pathtracer " "$work/srun.log") == 2 && $(grep -c -- "--resume$" "$work/srun.log") == 1 ]] ||
        { cat "$work/srun.log"; fail "srun was not called twice with --kill-on-bad-exit=1, the second time with --resume"; }
    # In the faked job with Open MPI's mpirun as the launcher (WQ_LAUNCHER=mpirun): its SLURM flags.
    killed_render 1 slurm-mpirun env SLURM_JOB_ID=4242 SLURM_NTASKS=2 SLURM_CPUS_PER_TASK=1 WQ_LAUNCHER=mpirun \
        "$wq_run" --threads-flag --threads --restarts 1 "$pathtracer"
    grep -q "^wq-run: mpirun -np 2 --map-by slot:PE=1 --bind-to core " "$work/err" ||
        { cat "$work/err"; fail "WQ_LAUNCHER=mpirun in a SLURM job did not use mpirun's SLURM flags"; }
}

case $part in
    usage) usage_part ;;
    failing) failing_part ;;
    kill) kill_part ;;
    *) fail "no part '$part': usage, failing or kill" ;;
esac
