#!/usr/bin/env bash
# Runs an example under MPI once per strategy (master_worker with several chunk policies), each with
# its own --check against a serial computation, and, if a reference program is given, compares the
# example's output file with the reference's byte for byte (the C Mandelbrot against the C++ one).
#
#   every_strategy.sh OUT_DIR REFERENCE|- -- LAUNCHER... -- PROGRAM ARGS...
#
# With a REFERENCE, PROGRAM and REFERENCE are both run with ARGS --output FILE and the files compared.
set -uo pipefail
if [[ $# -lt 5 || $3 != -- ]]; then
    echo "usage: $0 OUT_DIR REFERENCE|- -- LAUNCHER... -- PROGRAM ARGS..." >&2
    exit 2
fi
out_dir=$1 reference=$2
shift 3
launcher=()
while [[ $# -gt 0 && $1 != -- ]]; do
    launcher+=("$1")
    shift
done
shift
program=("$@")
mkdir -p "$out_dir"

fail() {
    echo "every_strategy: $*" >&2
    exit 1
}

if [[ $reference != - ]]; then
    "${launcher[@]}" "$reference" "${program[@]:1}" --output "$out_dir/reference.pgm" >/dev/null ||
        fail "the reference $reference failed"
fi
# Every strategy once; master_worker's default policy (awf-c) is the examples' own tests' case.
for case in static_block: static_cyclic: random: work_stealing: adaptive: master_worker:ss master_worker:af; do
    strategy=${case%%:*} chunk=${case#*:}
    args=(--strategy "$strategy")
    [[ -n $chunk ]] && args+=(--chunk "$chunk")
    output=()
    [[ $reference != - ]] && output=(--output "$out_dir/$strategy-$chunk.pgm")
    echo "+ ${launcher[*]} ${program[*]} ${args[*]} --check ${output[*]}"
    "${launcher[@]}" "${program[@]}" "${args[@]}" --check "${output[@]}" || fail "$strategy $chunk failed"
    if [[ $reference != - ]]; then
        cmp "$out_dir/reference.pgm" "$out_dir/$strategy-$chunk.pgm" ||
            fail "$strategy $chunk: the image differs from the reference's"
    fi
done
echo "every_strategy: every strategy passed its check"
