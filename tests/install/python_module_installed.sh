#!/usr/bin/env bash
# The installed Python module: `cmake --install --component python` into a fresh prefix must put wq
# where the interpreter looks for that prefix's modules (site.getsitepackages([prefix]), the folders
# python3 itself searches for /usr and /usr/local), and that module, imported from there and not from
# the build tree, must run wq.map under MPI.
#
#   python_module_installed.sh CMAKE BUILD_DIR PREFIX PYTHON -- LAUNCHER...
set -uo pipefail

if [[ $# -lt 5 || $5 != -- ]]; then
    echo "usage: $0 CMAKE BUILD_DIR PREFIX PYTHON -- LAUNCHER..." >&2
    exit 2
fi
cmake=$1 build_dir=$2 prefix=$3 python=$4
shift 5
launcher=("$@")

fail() {
    echo "python_module_installed: $*" >&2
    exit 1
}

rm -rf "$prefix"
"$cmake" --install "$build_dir" --prefix "$prefix" --component python || fail "cmake --install failed"
installed=$(find "$prefix" -name 'wq*.so' -print)
[[ -n $installed ]] || fail "no wq*.so under $prefix"
echo "installed: $installed"

# The folders python3 searches for modules of this prefix, one per line.
site_dirs=$("$python" -c 'import site, sys; print("\n".join(site.getsitepackages([sys.argv[1]])))' "$prefix") ||
    fail "python3 cannot list its site folders"
echo "python3's site folders for $prefix:"
echo "$site_dirs"
in_site=0
while IFS= read -r dir; do
    [[ $(dirname "$installed") == "$dir" ]] && in_site=1
done <<<"$site_dirs"
[[ $in_site -eq 1 ]] || fail "$installed is in none of python3's site folders for $prefix"

# Import it as python3 would with that prefix's site folders, and nothing of the build tree.
program='
import site, sys
site.addsitedir(sys.argv[1])
import wq
assert wq.__file__.startswith(sys.argv[2]), wq.__file__
squares = wq.map(lambda i: i * i, 100, strategy="work_stealing")
from mpi4py import MPI
if MPI.COMM_WORLD.rank == 0:
    assert squares == [i * i for i in range(100)], squares
    print("imported", wq.__file__, "and mapped 100 items on", MPI.COMM_WORLD.size, "ranks")
'
output=$(env -u PYTHONPATH "${launcher[@]}" "$python" -c "$program" "$(dirname "$installed")" "$prefix" 2>&1)
status=$?
echo "$output"
[[ $status -eq 0 ]] || fail "the installed module failed under MPI (status $status)"
grep -q "^imported $prefix.* and mapped 100 items on 2 ranks$" <<<"$output" ||
    fail "expected 'imported $prefix... and mapped 100 items on 2 ranks' from rank 0"
