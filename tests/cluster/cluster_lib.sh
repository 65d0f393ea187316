# shellcheck shell=bash
# What the cluster tests share (source it): starting an MPI job across the nodes of the emulated
# cluster that scripts/test-cluster made, and checking that each rank ran on the node it was meant
# for, so that a test fails if its job ran on one host.
#
# The cluster is described by the environment scripts/test-cluster exports:
#   WQ_CLUSTER_PREFIX   the nodes are network namespaces PREFIX-n1 .. PREFIX-nN, hostnames alike
#   WQ_CLUSTER_NODES    N
# Without them (a plain `ctest`), every cluster test is skipped (exit status 77).

cluster_here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
cluster_prefix=${WQ_CLUSTER_PREFIX:-}
cluster_nodes=${WQ_CLUSTER_NODES:-0}
# Seconds a job may take before mpirun kills all its ranks (a backstop under ctest's TIMEOUT).
cluster_job_timeout_s=${WQ_CLUSTER_JOB_TIMEOUT_S:-100}

cluster_fail() {
    echo "${cluster_test_name:-cluster}: $*" >&2
    exit 1
}

# Exits with 77 (ctest's SKIP_RETURN_CODE for these tests) unless the cluster is up with at least
# `$1` nodes; makes the test's scratch folder, removed on exit with every process still using it.
cluster_require() {
    local want=$1
    if [[ -z $cluster_prefix || $cluster_nodes -lt 1 ]]; then
        echo "not on the emulated cluster (run scripts/test-cluster, as root): skipped" >&2
        exit 77
    fi
    ((cluster_nodes >= want)) || { echo "needs $want nodes, the cluster has $cluster_nodes: skipped" >&2; exit 77; }
    local k
    for k in $(seq "$want"); do
        ip netns list | grep -qw "^$(cluster_node "$k")" || cluster_fail "node $(cluster_node "$k") is missing"
    done
    cluster_work=$(mktemp -d "${TMPDIR:-/tmp}/wq-cluster.XXXXXX")
    trap 'cluster_cleanup' EXIT
}

cluster_cleanup() {
    local pids
    pids=$(pgrep -f "$cluster_work/" || true)
    [[ -z $pids ]] || kill -KILL $pids 2>/dev/null || true
    rm -rf "$cluster_work"
}

# The name (namespace and hostname) of node `$1` (1-based).
cluster_node() { echo "$cluster_prefix-n$1"; }

# Prints mpirun's --host list and rank count for LAYOUT: "NxR" (N nodes with R ranks each) or
# "R1,R2,..." (R1 ranks on node 1, R2 on node 2, ...): sets cluster_hosts, cluster_np and
# cluster_rank_node (the node each rank must run on, Open MPI filling each node's slots in turn).
cluster_parse_layout() {
    local layout=$1 counts=() k r
    if [[ $layout =~ ^([1-9])x([1-9])$ ]]; then
        for _ in $(seq "${BASH_REMATCH[1]}"); do counts+=("${BASH_REMATCH[2]}"); done
    elif [[ $layout =~ ^[1-9](,[1-9])*$ ]]; then
        IFS=, read -r -a counts <<<"$layout"
    else
        cluster_fail "bad layout '$layout' (NxR or R1,R2,...)"
    fi
    ((${#counts[@]} <= cluster_nodes)) || cluster_fail "layout $layout needs ${#counts[@]} nodes"
    cluster_hosts="" cluster_np=0 cluster_rank_node=()
    for k in "${!counts[@]}"; do
        cluster_hosts+="${cluster_hosts:+,}$(cluster_node $((k + 1))):${counts[$k]}"
        for ((r = 0; r < counts[k]; ++r)); do cluster_rank_node+=("$(cluster_node $((k + 1)))"); done
        cluster_np=$((cluster_np + counts[k]))
    done
}

# cluster_mpirun LAYOUT PROGRAM [ARGS...]: runs the job from node 1 over the cluster's TCP (shared
# memory between ranks of one node), rank placement recorded in $cluster_work/where.<n>/ for
# cluster_check_hosts; returns mpirun's status. Sets cluster_where to that folder.
cluster_job=0
cluster_mpirun() {
    local layout=$1
    shift
    cluster_parse_layout "$layout"
    cluster_job=$((cluster_job + 1))
    cluster_where=$cluster_work/where.$cluster_job
    mkdir -p "$cluster_where"
    local first
    first=$(cluster_node 1)
    ip netns exec "$first" unshare --uts /bin/sh -c 'hostname "$0" && exec "$@"' "$first" \
        mpirun --mca plm_rsh_agent "$cluster_here/rsh_agent.sh" \
        --mca btl tcp,vader,self --mca btl_tcp_if_include eth0 --mca oob_tcp_if_include eth0 \
        --timeout "$cluster_job_timeout_s" -np "$cluster_np" --host "$cluster_hosts" \
        "$cluster_here/where.sh" "$cluster_where" "$@"
}

# Fails unless every rank of the last cluster_mpirun job ran on the node its layout gave it, on at
# least two distinct hosts none of which is this machine's own hostname.
cluster_check_hosts() {
    local where=${1:-$cluster_where} rank seen=() host
    for rank in "${!cluster_rank_node[@]}"; do
        [[ -f $where/rank.$rank ]] || cluster_fail "rank $rank of the job never started"
        host=$(<"$where/rank.$rank")
        [[ $host == "${cluster_rank_node[$rank]}" ]] ||
            cluster_fail "rank $rank ran on '$host', not on ${cluster_rank_node[$rank]}"
        [[ $host != "$(hostname)" ]] || cluster_fail "rank $rank ran on this machine's own hostname"
        seen+=("$host")
    done
    local distinct
    distinct=$(printf '%s\n' "${seen[@]}" | sort -u | wc -l)
    ((distinct >= 2)) || cluster_fail "the job ran on $distinct host only"
}

# The number of nodes LAYOUT uses.
cluster_count_nodes() {
    local layout=$1
    if [[ $layout =~ ^([1-9])x[1-9]$ ]]; then
        echo "${BASH_REMATCH[1]}"
    else
        local parts
        IFS=, read -r -a parts <<<"$layout"
        echo "${#parts[@]}"
    fi
}
