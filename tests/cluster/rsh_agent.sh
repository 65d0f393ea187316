#!/usr/bin/env bash
# Open MPI's remote launcher for the emulated cluster of scripts/test-cluster, in place of ssh
# (`mpirun --mca plm_rsh_agent THIS`). Open MPI calls it as an rsh agent:
#
#   rsh_agent.sh [-x] [ssh options...] HOST COMMAND...
#
# and it runs COMMAND inside the network namespace named HOST, in a UTS namespace of its own whose
# hostname is HOST, so that Open MPI's daemon there sees a node of that name. Only the cluster's own
# nodes are accepted (WQ_CLUSTER_PREFIX-n1.., the names scripts/test-cluster made), so a mistake never
# reaches another host. The environment goes with the command (no ssh in between), which is what
# lets mpirun's OMPI_* settings reach the remote daemons.
set -euo pipefail

prefix=${WQ_CLUSTER_PREFIX:-wqc}
# Options before the host name, as ssh would take them: Open MPI passes -x (no X11) and nothing else
# by default, but a user's plm_rsh_args may add more; each one is a flag without a value here.
while [[ $# -gt 0 && $1 == -* ]]; do
    shift
done
if [[ $# -lt 2 ]]; then
    echo "rsh_agent.sh: usage: rsh_agent.sh [-x] HOST COMMAND..." >&2
    exit 2
fi
host=$1
shift
if [[ ! $host =~ ^${prefix}-n[0-9]+$ ]] || ! ip netns list | grep -qw "^$host"; then
    echo "rsh_agent.sh: '$host' is not a node of the emulated cluster '$prefix' (scripts/test-cluster makes them)" >&2
    exit 2
fi
# ssh hands the remote shell one command line: the words joined by spaces, parsed again there.
exec ip netns exec "$host" unshare --uts /bin/sh -c "hostname '$host' && exec $*"
