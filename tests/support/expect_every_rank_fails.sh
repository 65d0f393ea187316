#!/usr/bin/env bash
# Runs one failing test of an MPI GoogleTest program under mpiexec and passes only if every rank
# exits non-zero and rank 0's output names the rank(s) the test failed on and shows their message.
#
#   expect_every_rank_fails.sh RANKS FAILED_ON MESSAGE -- LAUNCHER... -- PROGRAM [ARGS...]
#
# LAUNCHER is the whole mpiexec command before the program, its rank count included
# (mpiexec -n RANKS ...).
# FAILED_ON is what rank 0 must print after "failed on rank(s) "; MESSAGE must appear in its output.
# Each rank runs under a small shell that prints "rank-exit <rank> <status>" and then exits 0, so that
# mpiexec does not kill the slower ranks when the first one exits non-zero.
set -uo pipefail

ranks=$1 failed_on=$2 message=$3
shift 3
[[ $1 == -- ]] || { echo "usage: $0 RANKS FAILED_ON MESSAGE -- LAUNCHER... -- PROGRAM [ARGS...]" >&2; exit 2; }
shift
launcher=()
while [[ $# -gt 0 && $1 != -- ]]; do
    launcher+=("$1")
    shift
done
shift  # the second --

output=$(mktemp)
trap 'rm -f "$output"' EXIT
# OMPI_COMM_WORLD_RANK is Open MPI's, PMI_RANK MPICH's.
"${launcher[@]}" bash -c \
    '"$@"; status=$?; echo "rank-exit ${OMPI_COMM_WORLD_RANK:-${PMI_RANK:-unknown}} $status"' \
    rank-shell "$@" >"$output" 2>&1
launcher_status=$?
cat "$output"

failures=0
fail() {
    echo "expect_every_rank_fails: $*" >&2
    failures=$((failures + 1))
}
[[ $launcher_status -eq 0 ]] || fail "the launcher itself failed with status $launcher_status"
for ((rank = 0; rank < ranks; ++rank)); do
    status=$(sed -n "s/^rank-exit $rank \([0-9]*\)\$/\1/p" "$output")
    if [[ -z $status ]]; then
        fail "rank $rank printed no exit status"
    elif [[ $status -eq 0 ]]; then
        fail "rank $rank exited 0 although a test failed on rank(s) $failed_on"
    fi
done
grep -q "failed on rank(s) $failed_on of $ranks\$" "$output" ||
    fail "rank 0 did not report 'failed on rank(s) $failed_on of $ranks'"
grep -qF -- "$message" "$output" || fail "the failing rank's message '$message' is not in the output"
grep -q '^\[  FAILED  \]' "$output" || fail "GoogleTest reported no failed test"
if [[ $failures -gt 0 ]]; then
    exit 1
fi
echo "expect_every_rank_fails: every one of $ranks ranks exited non-zero; rank 0 reported rank(s) $failed_on"
