#!/usr/bin/env bash
# One node on a slow link beside fast ones: node 3's link is capped to 100 Mbit/s both ways with
# tbf, and renders spread over the three nodes must still give the serial checksum, with rows having
# travelled through the capped link (its tbf counters must have grown by at least those rows). The
# link's previous state is put back afterwards. Skipped (77) outside scripts/test-cluster.
#
#   capped_node.sh PATHTRACER
set -uo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/cluster_lib.sh"
pathtracer=$1
cluster_test_name=capped_node
cluster_require 3

slow=$(cluster_node 3)
bridge_end=$cluster_prefix-v3
rate=100mbit
restore_cap() {
    if [[ -n ${WQ_CLUSTER_BANDWIDTH:-} ]]; then
        ip netns exec "$slow" tc qdisc replace dev eth0 root tbf rate "$WQ_CLUSTER_BANDWIDTH" burst 64kb latency 50ms
        tc qdisc replace dev "$bridge_end" root tbf rate "$WQ_CLUSTER_BANDWIDTH" burst 64kb latency 50ms
    else
        ip netns exec "$slow" tc qdisc del dev eth0 root 2>/dev/null
        tc qdisc del dev "$bridge_end" root 2>/dev/null
    fi
}
trap 'restore_cap; cluster_cleanup' EXIT
ip netns exec "$slow" tc qdisc replace dev eth0 root tbf rate "$rate" burst 64kb latency 50ms ||
    cluster_fail "cannot cap $slow's link with tbf"
tc qdisc replace dev "$bridge_end" root tbf rate "$rate" burst 64kb latency 50ms || cluster_fail "cannot cap $bridge_end"

# Bytes that left node 3 through its capped link so far (tbf's counter).
sent_by_slow_node() {
    ip netns exec "$slow" tc -s qdisc show dev eth0 | awk '/qdisc tbf/ { tbf = 1 } tbf && /Sent/ { print $2; exit }'
}

width=96 height=72
image=(--width "$width" --height "$height" --spp 4 --threads 1 --quiet --checksum)
serial=$("$pathtracer" --strategy serial "${image[@]}") || cluster_fail "the serial render failed"
for strategy in master_worker work_stealing adaptive static_cyclic; do
    before=$(sent_by_slow_node)
    cluster_mpirun 2,1,1 "$pathtracer" "${image[@]}" --strategy "$strategy" >"$cluster_work/out" 2>&1 ||
        { cat "$cluster_work/out"; cluster_fail "$strategy failed"; }
    cluster_check_hosts
    got=$(grep '^checksum:' "$cluster_work/out")
    [[ $got == "$serial" ]] || { cat "$cluster_work/out"; cluster_fail "$strategy gave '$got', the serial render '$serial'"; }
    sent=$(($(sent_by_slow_node) - before))
    # Node 3's rank renders at least one row of the 72 and sends it to rank 0.
    ((sent >= width * 3)) || cluster_fail "$strategy: only $sent bytes left $slow through its capped link"
    echo "$cluster_test_name: $strategy: $got; $sent bytes left $slow through its $rate link"
done
