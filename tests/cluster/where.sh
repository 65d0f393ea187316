#!/usr/bin/env bash
# Runs PROGRAM after writing this process's hostname to DIR/rank.<MPI rank>, so that a cluster test
# can check afterwards where each rank of its job ran (cluster_lib.sh, cluster_check_hosts).
#
#   where.sh DIR PROGRAM [ARGS...]
set -euo pipefail
dir=$1
shift
rank=${OMPI_COMM_WORLD_RANK:-${PMIX_RANK:-}}
if [[ -z $rank ]]; then
    echo "where.sh: not started by mpirun (no OMPI_COMM_WORLD_RANK)" >&2
    exit 2
fi
hostname >"$dir/rank.$rank"
exec "$@"
