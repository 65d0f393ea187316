#!/usr/bin/env bash
# The image's bits do not depend on the instruction-set level (PT_ARCH): builds the path tracer again
# for baseline x86-64 (SSE2, 2 doubles per vector) and, where the default build is x86-64-v4 (8), for
# x86-64-v3 (AVX2, 4), and compares their checksums with the default build's on a few images, with
# both integrators and both kernels, on the Cornell box and on some of the scene files (shapes.json:
# cylinders and triangles, intersected per lane by the scalar code whatever the vector width).
#
#   same_bits_at_baseline.sh SOURCE_DIR BUILD_DIR PATHTRACER DEFAULT_LEVEL CXX_COMPILER
#
# The builds go to BUILD_DIR/arch-<level> and are kept, so a second run only re-checks. Exits 77
# (skipped) when the default build is itself baseline x86-64: there is nothing to compare.
set -euo pipefail
source_dir=$1
build_root=$2
default_exe=$3
default_level=$4
cxx=$5

case "$default_level" in
    x86-64) echo "skipped: the default build is itself baseline x86-64"; exit 77 ;;
    x86-64-v4) levels=(x86-64 x86-64-v3) ;;
    *) levels=(x86-64) ;;
esac
exes=()
for level in "${levels[@]}"; do
    build_dir=$build_root/arch-$level
    cmake -S "$source_dir" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release -DPT_ARCH="$level" \
        -DCMAKE_CXX_COMPILER="$cxx" -DWQ_BUILD_TESTS=OFF -DWQ_BUILD_BENCHMARKS=OFF -DWQ_BUILD_EXAMPLES=OFF \
        >"$build_dir.configure.log" 2>&1 || { cat "$build_dir.configure.log"; exit 1; }
    cmake --build "$build_dir" --target pathtracer >"$build_dir.build.log" 2>&1 ||
        { tail -50 "$build_dir.build.log"; exit 1; }
    exes+=("$build_dir/pathtracer/pathtracer")
done

checksum() {
    "$@" --strategy serial --checksum --quiet | sed -n 's/^checksum: //p'
}

status=0
printf '%-44s %-18s' "image" "$default_level"
printf ' %-18s' "${levels[@]}"
printf ' %s\n' "same"
while read -r width height spp threads integrator kernel scene; do
    args=(--width "$width" --height "$height" --spp "$spp" --threads "$threads" --integrator "$integrator"
          --kernel "$kernel")
    # An optional seventh column names a scene file of pathtracer/scenes/ (else the built-in box).
    if [[ -n "${scene:-}" ]]; then
        args+=(--scene "$source_dir/pathtracer/scenes/$scene.json")
    fi
    ours=$(checksum "$default_exe" "${args[@]}")
    printf '%-44s %-18s' "${scene:-cornell} ${width}x${height} ${spp} spp, ${threads} thr, $integrator, $kernel" "$ours"
    same=yes
    for exe in "${exes[@]}"; do
        theirs=$(checksum "$exe" "${args[@]}")
        printf ' %-18s' "$theirs"
        if [[ -z "$ours" || "$ours" != "$theirs" ]]; then
            same=NO
            status=1
        fi
    done
    printf ' %s\n' "$same"
done <<'IMAGES'
256 192 64 1 path packet
37 23 8 2 path packet
64 48 16 1 nee packet
33 17 12 2 nee scalar
19 11 20 1 path scalar
32 24 8 2 nee packet sky
32 24 8 1 path packet forest
24 18 8 2 path scalar wada2
32 24 8 1 nee packet nightsky
32 24 8 2 nee packet shapes
27 19 8 1 path packet shapes
IMAGES
exit "$status"
