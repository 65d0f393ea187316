#!/usr/bin/env bash
# A node lost in the middle of a render with --checkpoint: every process in node 2's namespace is
# killed with SIGKILL (its Open MPI daemon and its ranks, as when a machine dies), the job must end
# rather than hang, and a resumed render on another layout must give the serial checksum having
# rendered only the rows the checkpoint lacked. Skipped (77) outside scripts/test-cluster.
#
#   resume_after_node_loss.sh PATHTRACER
set -uo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/cluster_lib.sh"
pathtracer=$1
cluster_test_name=resume_after_node_loss
cluster_require 3

width=48 height=36
# The delay per row keeps the render going for a few seconds, long enough to be cut short.
common=(--width "$width" --height "$height" --spp 4 --random-delay 0.5 --checkpoint-interval 0.05 --quiet)
serial=$("$pathtracer" --strategy serial --width "$width" --height "$height" --spp 4 --checksum --quiet) ||
    cluster_fail "the serial render failed"
checkpoint=$cluster_work/render.ckpt
size_of() { stat -c %s "$1" 2>/dev/null || echo 0; }

cluster_mpirun 2x2 "$pathtracer" "${common[@]}" --strategy work_stealing --checkpoint "$checkpoint" \
    --checksum >"$cluster_work/killed.out" 2>&1 &
job=$!
# The job runs in a subshell: its placement folder is where.1, and this shell's next job is the 2nd.
cluster_job=1
first_where=$cluster_work/where.1
# Wait until all four ranks are up and the checkpoint has grown past its header: some rows are in
# (a row of a --checksum render is only its 8-byte digest and its record's frame).
header=0
for _ in $(seq 400); do
    ((header == 0)) && header=$(size_of "$checkpoint")
    (($(ls "$first_where" 2>/dev/null | wc -l) == 4 && header > 0 && $(size_of "$checkpoint") > header)) && break
    kill -0 "$job" 2>/dev/null || break
    sleep 0.025
done
kill -0 "$job" 2>/dev/null || { cat "$cluster_work/killed.out"; cluster_fail "the render ended before node 2 could be killed"; }
cluster_parse_layout 2x2
cluster_check_hosts "$first_where"
victims=$(ip netns pids "$(cluster_node 2)")
[[ -n $victims ]] || cluster_fail "no process in $(cluster_node 2) to kill"
echo "$cluster_test_name: killing every process of $(cluster_node 2): $(ps -o comm= -p "${victims//$'\n'/,}" | sort | uniq -c | xargs)"
# shellcheck disable=SC2086
kill -KILL $victims
for _ in $(seq 300); do
    kill -0 "$job" 2>/dev/null || break
    sleep 0.1
done
kill -0 "$job" 2>/dev/null && cluster_fail "the job was still running 30 s after node 2 was killed"
wait "$job" && cluster_fail "the job whose node 2 was killed exited with status 0"
rows_before=$(size_of "$checkpoint")

stats=$cluster_work/stats.json
cluster_mpirun 3x1 "$pathtracer" "${common[@]}" --strategy master_worker --checkpoint "$checkpoint" --resume \
    --checksum --stats "$stats" >"$cluster_work/resumed.out" 2>&1 ||
    { cat "$cluster_work/resumed.out"; cluster_fail "the resumed render failed"; }
cluster_check_hosts
out=$(<"$cluster_work/resumed.out")
got=$(grep '^checksum:' <<<"$out")
[[ $got == "$serial" ]] || { echo "$out"; cluster_fail "resumed to '$got', the serial render is '$serial'"; }
read -r replayed rendered < <(/usr/bin/python3 -c '
import json, sys
ranks = json.load(open(sys.argv[1]))
# Results that arrived twice (a re-issued item, Options::reissue) are counted in items: not rendered anew.
print(ranks[0]["replayed_items"], sum(r["items"] - r.get("duplicate_items", 0) for r in ranks))' "$stats")
((replayed > 0)) || cluster_fail "the resume replayed no row of the $rows_before-byte checkpoint"
((replayed + rendered == height)) || cluster_fail "replayed $replayed rows and rendered $rendered, not $height in all"
echo "$cluster_test_name: killed with a $rows_before-byte checkpoint; resumed on 3 nodes: $replayed rows replayed, $rendered rendered, $got"
