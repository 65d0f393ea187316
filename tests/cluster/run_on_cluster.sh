#!/usr/bin/env bash
# Runs one MPI program across the emulated cluster and fails if it fails or if its ranks did not run
# on the nodes LAYOUT gives them (cluster_lib.sh). Skipped (77) outside scripts/test-cluster.
#
#   run_on_cluster.sh LAYOUT PROGRAM [ARGS...]      LAYOUT: NxR or R1,R2,... ranks per node
set -uo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/cluster_lib.sh"
cluster_test_name="run_on_cluster $1"
layout=$1
shift
nodes_needed=$(cluster_count_nodes "$layout")
cluster_require "$nodes_needed"
cluster_mpirun "$layout" "$@" || cluster_fail "the job failed (status $?): $*"
cluster_check_hosts
echo "$cluster_test_name: passed, ranks on $(cat "$cluster_where"/rank.* | sort | uniq -c | awk '{printf "%s%s x%s", sep, $2, $1; sep=", "}')"
