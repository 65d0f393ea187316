#!/usr/bin/env bash
# Resume after a killed render (--checkpoint, --resume), at one rank count, for every strategy: each
# render is killed twice with SIGKILL once its checkpoint has grown (first mpirun itself, then one
# rank: the last), resumed each time with another strategy's neighbour, and finished; the checksum
# must be the uninterrupted serial run's, and the finishing run's --stats must show that it rendered
# only the rows the checkpoint lacked. Then a checkpoint cut in the middle of a record, and one with a
# flipped byte, must still resume to the same checksum.
#
#   kill_and_resume.sh PATHTRACER RANKS -- LAUNCHER...     (LAUNCHER: mpiexec and its flags, no -n)
set -uo pipefail

if [[ $# -lt 4 || $3 != -- ]]; then
    echo "usage: $0 PATHTRACER RANKS -- LAUNCHER..." >&2
    exit 2
fi
pathtracer=$1 ranks=$2
shift 3
launcher=("$@")

fail() {
    echo "kill_and_resume: $*" >&2
    exit 1
}

work=$(mktemp -d)
trap 'pkill -KILL -f "$work/" 2>/dev/null; rm -rf "$work"' EXIT
width=48 height=36
# The per-row delay keeps a render going for about 2 s whatever the rank count; it is part of the
# render's identity, so every run of one checkpoint passes the same.
delay=$(awk -v r="$ranks" 'BEGIN { printf "%.3f", 0.1 * r }')
common=(--width "$width" --height "$height" --spp 4 --random-delay "$delay" --checkpoint-interval 0.05 --quiet)
serial=$("$pathtracer" --strategy serial --width "$width" --height "$height" --spp 4 --checksum --quiet) ||
    fail "the serial render failed"
strategies=(static_block static_cyclic random master_worker work_stealing adaptive)
header_bytes=$(( 8 + 8 + 8 + 8 ))  # a header's fixed part: any record makes the file larger

size_of() { stat -c %s "$1" 2>/dev/null || echo 0; }

# Waits until no process of this test's job is left (a killed mpirun can leave its ranks for a moment).
wait_for_job_gone() {
    for _ in $(seq 100); do
        pgrep -f "$work/" >/dev/null || return 0
        sleep 0.1
    done
    pgrep -af "$work/"
    fail "processes of a killed render were still running after 10 s"
}

# Starts a render in the background; `job` is its launcher's pid.
start() {
    setsid "${launcher[@]}" -n "$ranks" "$pathtracer" "$@" >"$work/out" 2>&1 &
    job=$!
}

# Kills the job with SIGKILL once the checkpoint is larger than `above` bytes: `mpirun` or `rank`.
kill_when_grown() {
    local checkpoint=$1 above=$2 target=$3
    for _ in $(seq 400); do
        (( $(size_of "$checkpoint") > above )) && break
        kill -0 "$job" 2>/dev/null || break
        sleep 0.025
    done
    if ! kill -0 "$job" 2>/dev/null; then
        wait "$job"
        return 1  # finished before the kill: the caller says so
    fi
    if [[ $target == rank ]]; then
        local victim
        victim=$(pgrep -f "$work/" | grep -vx "$job" | sort -n | tail -1)
        [[ -n $victim ]] || victim=$job
        kill -KILL "$victim"
    else
        kill -KILL "$job"
    fi
    wait "$job" 2>/dev/null
    wait_for_job_gone
    return 0
}

kills=0
for k in "${!strategies[@]}"; do
    strategy=${strategies[$k]}
    next=${strategies[$(( (k + 1) % ${#strategies[@]} ))]}
    checkpoint=$work/$strategy.ckpt
    start "${common[@]}" --strategy "$strategy" --checkpoint "$checkpoint" --checksum
    if kill_when_grown "$checkpoint" "$header_bytes" mpirun; then
        kills=$((kills + 1))
        grown=$(size_of "$checkpoint")
        start "${common[@]}" --strategy "$next" --checkpoint "$checkpoint" --resume --checksum
        if kill_when_grown "$checkpoint" "$grown" rank; then
            kills=$((kills + 1))
        fi
    fi
    stats=$work/$strategy.stats.json
    out=$("${launcher[@]}" -n "$ranks" "$pathtracer" "${common[@]}" --strategy "$strategy" --checkpoint "$checkpoint" \
        --resume --checksum --stats "$stats" 2>&1) || { echo "$out"; fail "$strategy: the last resume failed"; }
    [[ $(grep '^checksum:' <<<"$out") == "$serial" ]] ||
        { echo "$out"; fail "$strategy at $ranks ranks: resumed to '$(grep '^checksum:' <<<"$out")', the serial run is '$serial'"; }
    read -r replayed rendered < <(/usr/bin/python3 -c '
import json, sys
ranks = json.load(open(sys.argv[1]))
print(ranks[0]["replayed_items"], sum(r["items"] - r.get("duplicate_items", 0) for r in ranks))' "$stats")
    (( replayed + rendered == height )) ||
        fail "$strategy: the last resume rendered $rendered rows and replayed $replayed, not $height in all"
    echo "kill_and_resume: $strategy at $ranks ranks: killed, resumed, last run replayed $replayed rows and rendered $rendered; checksum right"
done
(( kills >= ${#strategies[@]} )) || fail "only $kills kills happened: the renders ended too soon to be killed"

# A checkpoint cut inside a record, and one with a flipped byte: a whole checkpoint damaged, resumed.
whole=$work/whole.ckpt
"${launcher[@]}" -n "$ranks" "$pathtracer" --width "$width" --height "$height" --spp 4 --random-delay "$delay" \
    --quiet --strategy master_worker --checkpoint "$whole" --checksum >/dev/null || fail "the whole render failed"
size=$(size_of "$whole")
cp "$whole" "$work/torn.ckpt" && truncate -s $(( size * 3 / 5 + 7 )) "$work/torn.ckpt"
cp "$whole" "$work/flipped.ckpt"
printf '\xff' | dd of="$work/flipped.ckpt" bs=1 seek=$(( size / 2 )) conv=notrunc status=none
for damaged in torn flipped; do
    out=$("${launcher[@]}" -n "$ranks" "$pathtracer" --width "$width" --height "$height" --spp 4 --random-delay "$delay" \
        --strategy work_stealing --checkpoint "$work/$damaged.ckpt" --resume --checksum 2>&1) ||
        { echo "$out"; fail "resuming the $damaged checkpoint failed"; }
    [[ $(grep '^checksum:' <<<"$out") == "$serial" ]] || { echo "$out"; fail "the $damaged checkpoint resumed to a wrong image"; }
    grep -q "wq: warning: journal .* cut off" <<<"$out" || { echo "$out"; fail "no warning for the $damaged checkpoint"; }
    echo "kill_and_resume: the $damaged checkpoint resumed to the serial checksum, with: $(grep 'wq: warning' <<<"$out")"
done
echo "kill_and_resume: $kills kills at $ranks ranks, every resume right"
