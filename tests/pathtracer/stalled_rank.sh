#!/usr/bin/env bash
# A stopped rank costs only its own rows (libwq's Options::reissue, --silent-rank): at 2 ranks, for
# several strategies, rank 1 is stopped with SIGSTOP once rows are arriving at rank 0, and
#  1. continued a few seconds later: the job ends with status 0, the serial checksum, and a note
#     naming rank 1 as left behind and come back;
#  2. never continued: the image is still written with the serial checksum, and the job ends by
#     itself with status 3 and one line naming rank 1 (--left-behind-wait), leaving no process.
# Only the processes this script started are signalled, by pid. Nothing here asserts on time: the
# waits below are bounds after which the test fails instead of hanging.
#
#   stalled_rank.sh PATHTRACER -- LAUNCHER...     (LAUNCHER: mpiexec and its flags, no -n)
set -uo pipefail

if [[ $# -lt 3 || $2 != -- ]]; then
    echo "usage: $0 PATHTRACER -- LAUNCHER..." >&2
    exit 2
fi
pathtracer=$1
shift 2
launcher=("$@")

work=$(mktemp -d)
pids_started=()
cleanup() {
    # Continue and end whatever this script started and is still there (a stopped rank ignores SIGTERM).
    for pid in "${pids_started[@]}"; do
        kill -CONT "$pid" 2>/dev/null
        kill -KILL "$pid" 2>/dev/null
    done
    rm -rf "$work"
}
trap cleanup EXIT

fail() {
    echo "stalled_rank: $*" >&2
    [[ -f $work/err ]] && sed 's/^/  stderr: /' "$work/err" >&2
    exit 1
}

width=48 height=64
# The per-row delay makes the render last about two seconds at 2 ranks, so that rank 1 is stopped
# while it holds rows; it is part of the render's identity, so the serial run passes it too.
common=(--width "$width" --height "$height" --spp 4 --random-delay 0.06 --threads 1)
serial=$("$pathtracer" --strategy serial "${common[@]}" --checksum --quiet | sed -n "s/^checksum: //p") || fail "the serial render failed"
[[ -n $serial ]] || fail "the serial render printed no checksum"

# The pid of rank `1` of the job whose launcher is `job`.
rank_pid() {
    local job=$1 rank=$2 pid
    for pid in $(pgrep -P "$job"); do
        if tr '\0' '\n' <"/proc/$pid/environ" 2>/dev/null | grep -qx "OMPI_COMM_WORLD_RANK=$rank"; then
            echo "$pid"
            return 0
        fi
    done
    return 1
}

# Waits (at most 30 s) until rank 0 reports rows arriving, then stops rank 1; sets `stopped`.
stop_rank_1_once_rows_arrive() {
    local job=$1
    stopped=""
    for _ in $(seq 600); do
        kill -0 "$job" 2>/dev/null || fail "$strategy: the job ended before rank 1 could be stopped"
        if grep -qE '[1-9][0-9]*/[0-9]+ rows' "$work/err" 2>/dev/null; then
            stopped=$(rank_pid "$job" 1) || fail "$strategy: no process of rank 1 under the launcher"
            pids_started+=("$stopped")
            kill -STOP "$stopped"
            return 0
        fi
        sleep 0.05
    done
    fail "$strategy: no row reached rank 0 within 30 s"
}

# Waits at most `bound` seconds for the job to end; sets `status`.
wait_for_job() {
    local job=$1 bound=$2
    for _ in $(seq $((bound * 20))); do
        kill -0 "$job" 2>/dev/null || break
        sleep 0.05
    done
    kill -0 "$job" 2>/dev/null && fail "$strategy: the job had not ended after $bound s"
    wait "$job"
    status=$?
}

for strategy in master_worker work_stealing adaptive static_block; do
    # 1. Stopped, then continued after 3 s: the image is written without it; the job ends with it.
    : >"$work/err"
    setsid "${launcher[@]}" -n 2 "$pathtracer" "${common[@]}" --strategy "$strategy" --checksum \
        --progress-interval 0.05 --silent-rank 0.5 --left-behind-wait 30 --output "$work/a.png" \
        >"$work/out" 2>"$work/err" &
    job=$!
    pids_started+=("$job")
    stop_rank_1_once_rows_arrive "$job"
    for _ in $(seq 60); do  # 3 s, unless the job ends first (it must not: it waits for rank 1)
        kill -0 "$job" 2>/dev/null || break
        sleep 0.05
    done
    kill -CONT "$stopped"
    wait_for_job "$job" 60
    [[ $status -eq 0 ]] || fail "$strategy, rank 1 continued: exit status $status, not 0"
    grep -qx "checksum: $serial" "$work/out" || fail "$strategy, rank 1 continued: not the serial checksum $serial"
    [[ -s $work/a.png ]] || fail "$strategy, rank 1 continued: no image"
    if ! grep -q "rank 1 did not answer" "$work/err"; then
        # Rank 1 may have been stopped with nothing left to do but its done: then nothing waited for it.
        grep -q "note: rank 1" "$work/err" && fail "$strategy, rank 1 continued: an unexpected note"
    fi

    # 2. Stopped for good: the image is still written, and the job ends without rank 1.
    : >"$work/err"
    setsid "${launcher[@]}" -n 2 "$pathtracer" "${common[@]}" --strategy "$strategy" --checksum \
        --progress-interval 0.05 --silent-rank 0.5 --left-behind-wait 1 --output "$work/b.png" \
        >"$work/out" 2>"$work/err" &
    job=$!
    pids_started+=("$job")
    stop_rank_1_once_rows_arrive "$job"
    wait_for_job "$job" 60
    [[ $status -eq 3 ]] || fail "$strategy, rank 1 stopped for good: exit status $status, not 3"
    grep -qx "checksum: $serial" "$work/out" || fail "$strategy, rank 1 stopped for good: not the serial checksum"
    [[ -s $work/b.png ]] || fail "$strategy, rank 1 stopped for good: no image"
    grep -q "pathtracer: rank 1 did not answer" "$work/err" ||
        fail "$strategy, rank 1 stopped for good: no line naming rank 1"
    for _ in $(seq 100); do  # the launcher ends the stopped rank too
        [[ -d /proc/$stopped ]] && [[ $(awk '{print $3}' "/proc/$stopped/stat" 2>/dev/null) != Z ]] || break
        sleep 0.05
    done
    if [[ -d /proc/$stopped ]] && [[ $(awk '{print $3}' "/proc/$stopped/stat" 2>/dev/null) != Z ]]; then
        fail "$strategy, rank 1 stopped for good: its process was still there 5 s after the job ended"
    fi
    echo "stalled_rank: $strategy: continued and stopped for good, serial checksum both times"
done
