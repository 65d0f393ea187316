#!/usr/bin/env bash
# The installed pkg-config file: builds pkg_config_consumer.cpp against an installed libwq with
# `c++ ... $(pkg-config --cflags --libs wq)` and no CMake, as a user would, and runs it under MPI.
# Fails if wq.pc is missing, names another version or another prefix than the one installed to, gives
# flags that do not compile or link the program, or if the program does not compute the right sum
# on every rank of the launcher.
#
#   pkg_config_consumer.sh PKG_CONFIG PREFIX LIBDIR VERSION CXX SOURCE OUT_DIR -- LAUNCHER...
#
# LAUNCHER is the whole mpiexec command before the program, its rank count (2) included.
set -uo pipefail

if [[ $# -lt 9 || $8 != -- ]]; then
    echo "usage: $0 PKG_CONFIG PREFIX LIBDIR VERSION CXX SOURCE OUT_DIR -- LAUNCHER..." >&2
    exit 2
fi
pkg_config=$1 prefix=$2 libdir=$3 version=$4 cxx=$5 source=$6 out_dir=$7
shift 8
launcher=("$@")

fail() {
    echo "pkg_config_consumer: $*" >&2
    exit 1
}

pc_dir=$prefix/$libdir/pkgconfig
[[ -f $pc_dir/wq.pc ]] || fail "no wq.pc in $pc_dir"
export PKG_CONFIG_PATH=$pc_dir
echo "--- $pc_dir/wq.pc"
cat "$pc_dir/wq.pc"
echo "---"

found_version=$("$pkg_config" --modversion wq) || fail "pkg-config does not accept wq.pc"
[[ $found_version == "$version" ]] || fail "wq.pc says version '$found_version', the project is $version"
found_prefix=$("$pkg_config" --variable=prefix wq)
[[ $found_prefix == "$prefix" ]] || fail "wq.pc says prefix '$found_prefix', it was installed to $prefix"
flags=$("$pkg_config" --cflags --libs wq) || fail "pkg-config --cflags --libs wq failed"

mkdir -p "$out_dir"
program=$out_dir/pkg_config_consumer
rm -f "$program"
# $flags unquoted: split into words as `$(pkg-config ...)` on a command line is.
# shellcheck disable=SC2086
echo "+ $cxx -o $program $source" $flags
# shellcheck disable=SC2086
"$cxx" -o "$program" "$source" $flags || fail "the flags of wq.pc do not build a program that uses wq"

echo "+ ${launcher[*]} $program"
output=$("${launcher[@]}" "$program" 2>&1)
status=$?
echo "$output"
[[ $status -eq 0 ]] || fail "the program failed under MPI (status $status)"
grep -Eq '^ranks 2 sum 332833500 items per rank [1-9][0-9]* [1-9][0-9]*$' <<<"$output" ||
    fail "expected 'ranks 2 sum 332833500 items per rank <n> <n>' from rank 0"
echo "pkg_config_consumer: built with pkg-config only and ran on 2 ranks"
