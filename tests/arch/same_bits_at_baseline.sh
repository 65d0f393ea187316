#!/usr/bin/env bash
# The image's bits do not depend on the instruction-set level (PT_ARCH): builds the path tracer a
# second time for baseline x86-64 (SSE2, 2 doubles per vector, where the default build has 4 or 8)
# and compares the checksums of both builds on a few images, with both integrators and both kernels.
#
#   same_bits_at_baseline.sh SOURCE_DIR BUILD_DIR PATHTRACER DEFAULT_LEVEL
#
# The baseline build goes to BUILD_DIR/arch-x86-64 and is kept, so a second run only re-checks.
set -euo pipefail
source_dir=$1
build_dir=$2/arch-x86-64
default_exe=$3
default_level=$4

if [[ "$default_level" == "x86-64" ]]; then
    echo "note: the default build is itself x86-64; this compares it with a second x86-64 build"
fi
cmake -S "$source_dir" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release -DPT_ARCH=x86-64 \
    -DWQ_BUILD_TESTS=OFF -DWQ_BUILD_BENCHMARKS=OFF -DWQ_BUILD_EXAMPLES=OFF >"$build_dir.configure.log" 2>&1 ||
    { cat "$build_dir.configure.log"; exit 1; }
cmake --build "$build_dir" --target pathtracer >"$build_dir.build.log" 2>&1 ||
    { tail -50 "$build_dir.build.log"; exit 1; }
baseline_exe=$build_dir/pathtracer/pathtracer

checksum() {
    "$@" --strategy serial --checksum --quiet | sed -n 's/^checksum: //p'
}

status=0
printf '%-44s %-18s %-18s %s\n' "image" "$default_level" "x86-64" "same"
while read -r width height spp threads integrator kernel; do
    args=(--width "$width" --height "$height" --spp "$spp" --threads "$threads" --integrator "$integrator"
          --kernel "$kernel")
    ours=$(checksum "$default_exe" "${args[@]}")
    theirs=$(checksum "$baseline_exe" "${args[@]}")
    same=yes
    if [[ -z "$ours" || "$ours" != "$theirs" ]]; then
        same=NO
        status=1
    fi
    printf '%-44s %-18s %-18s %s\n' "${width}x${height} ${spp} spp, ${threads} thr, $integrator, $kernel" \
        "$ours" "$theirs" "$same"
done <<'IMAGES'
256 192 64 1 path packet
37 23 8 2 path packet
64 48 16 1 nee packet
33 17 12 2 nee scalar
19 11 20 1 path scalar
IMAGES
exit "$status"
