#!/usr/bin/env bash
# The path tracer across nodes with every strategy, master_worker in groups of 2 and 3 included:
# each render's checksum must be the serial render's, and so must its image file, byte for byte
# (a PNG, whose rows cross the network as 8-bit pixels, and for two strategies a PFM, floats), and
# each job's ranks must have run on the nodes LAYOUT gives them. Skipped (77) outside
# scripts/test-cluster.
#
#   pathtracer_strategies.sh PATHTRACER LAYOUT [THREADS]
set -uo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/cluster_lib.sh"
pathtracer=$1 layout=$2 threads=${3:-1}
cluster_test_name="pathtracer_strategies $layout"
cluster_require "$(cluster_count_nodes "$layout")"

image=(--width 40 --height 30 --spp 4 --threads "$threads" --quiet --checksum)
serial=$("$pathtracer" --strategy serial "${image[@]}" --output "$cluster_work/serial.png") ||
    cluster_fail "the serial render failed"
"$pathtracer" --strategy serial "${image[@]}" --output "$cluster_work/serial.pfm" >/dev/null ||
    cluster_fail "the serial PFM render failed"
configurations=(
    "--strategy static_block"
    "--strategy static_cyclic"
    "--strategy random --seed 7"
    "--strategy master_worker"
    "--strategy master_worker --chunk ss --group-size 2"
    "--strategy master_worker --chunk fac2 --group-size 3 --coordinator dedicated"
    "--strategy work_stealing --seed 3"
    "--strategy adaptive"
)
for configuration in "${configurations[@]}"; do
    # shellcheck disable=SC2206  # the configuration's words are options
    flags=($configuration)
    # Not in $(...): cluster_mpirun records the job's placement in this shell's variables.
    format=png
    [[ $configuration == "--strategy master_worker" || $configuration == --strategy\ work_stealing* ]] && format=pfm
    rm -f "$cluster_work/image.$format"
    cluster_mpirun "$layout" "$pathtracer" "${image[@]}" "${flags[@]}" --output "$cluster_work/image.$format" \
        >"$cluster_work/out" 2>&1 || { cat "$cluster_work/out"; cluster_fail "$configuration failed"; }
    out=$(<"$cluster_work/out")
    got=$(grep '^checksum:' <<<"$out")
    [[ $got == "$serial" ]] || { echo "$out"; cluster_fail "$configuration gave '$got', the serial render '$serial'"; }
    cmp -s "$cluster_work/image.$format" "$cluster_work/serial.$format" ||
        cluster_fail "$configuration wrote another $format than the serial render"
    cluster_check_hosts
    echo "$cluster_test_name: $configuration: $got and the serial $format on $cluster_hosts"
done
