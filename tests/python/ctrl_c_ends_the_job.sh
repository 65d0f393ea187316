#!/usr/bin/env bash
# Ctrl-C at the terminal ends a Python job promptly, whatever its ranks are doing: the launcher gets
# SIGINT (what a terminal sends it) while rank 0 only waits (coordinator "dedicated": it computes
# nothing, so it never runs Python during the map) and rank 1 is inside a 200 s map. The job must end
# within 30 s with a non-zero status and leave no rank behind.
#
#   ctrl_c_ends_the_job.sh PYTHON MODULE_DIR -- LAUNCHER...
set -uo pipefail

if [[ $# -lt 4 || $3 != -- ]]; then
    echo "usage: $0 PYTHON MODULE_DIR -- LAUNCHER..." >&2
    exit 2
fi
python=$1 module_dir=$2
shift 3
launcher=("$@")

fail() {
    echo "ctrl_c_ends_the_job: $*" >&2
    exit 1
}

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
marker="wq-ctrl-c-test-$$"
program="
import sys, time
from mpi4py import MPI
import wq
def slow(i):
    if i == 0:
        print('started', flush=True)
    time.sleep(0.2)
    return i
wq.map(slow, 1000, coordinator='dedicated', fingerprint='$marker')
print('the map ended', flush=True)
"
PYTHONPATH=$module_dir setsid "${launcher[@]}" "$python" -c "$program" >"$work/out" 2>&1 &
job=$!
for _ in $(seq 300); do
    grep -q started "$work/out" && break
    sleep 0.1
done
grep -q started "$work/out" || { kill -KILL -- -"$job" 2>/dev/null; cat "$work/out"; fail "the job never started"; }
sleep 0.5
start_ms=$(($(date +%s%N) / 1000000))
kill -INT "$job"
ended=0
for _ in $(seq 300); do
    if ! kill -0 "$job" 2>/dev/null; then
        ended=1
        break
    fi
    sleep 0.1
done
if [[ $ended -eq 0 ]]; then
    kill -KILL -- -"$job" 2>/dev/null
    cat "$work/out"
    fail "the job did not end within 30 s of SIGINT to the launcher"
fi
wait "$job"
status=$?
elapsed_ms=$(($(date +%s%N) / 1000000 - start_ms))
cat "$work/out"
[[ $status -ne 0 ]] || fail "the job exited 0 after SIGINT"
grep -q "the map ended" "$work/out" && fail "the map ran to its end despite SIGINT"
sleep 1
if pgrep -f "$marker" >/dev/null; then
    pgrep -af "$marker"
    pkill -KILL -f "$marker"
    fail "a rank outlived the job"
fi
echo "ctrl_c_ends_the_job: the job ended ${elapsed_ms} ms after SIGINT, status $status, no rank left"
