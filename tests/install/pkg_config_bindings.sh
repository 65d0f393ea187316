#!/usr/bin/env bash
# The installed pkg-config files of the C API and the Fortran module: builds the C consumer with
# `cc ... $(pkg-config --cflags --libs wq-c)` and the Fortran one with `gfortran ...
# $(pkg-config --cflags --libs wq-fortran)`, with no CMake, as a user would, and runs both on 2
# ranks. Fails if a .pc file is missing or names another version, if its flags do not build the
# program, or if a program does not print the right sum.
#
#   pkg_config_bindings.sh PKG_CONFIG PREFIX LIBDIR VERSION CC FC SOURCE_DIR OUT_DIR -- LAUNCHER...
set -uo pipefail

if [[ $# -lt 10 || $9 != -- ]]; then
    echo "usage: $0 PKG_CONFIG PREFIX LIBDIR VERSION CC FC SOURCE_DIR OUT_DIR -- LAUNCHER..." >&2
    exit 2
fi
pkg_config=$1 prefix=$2 libdir=$3 version=$4 cc=$5 fc=$6 source_dir=$7 out_dir=$8
shift 9
launcher=("$@")

fail() {
    echo "pkg_config_bindings: $*" >&2
    exit 1
}

export PKG_CONFIG_PATH=$prefix/$libdir/pkgconfig
mkdir -p "$out_dir"
build_and_run() { # MODULE COMPILER SOURCE EXPECTED
    local module=$1 compiler=$2 source=$3 expected=$4 flags program output
    [[ -f $PKG_CONFIG_PATH/$module.pc ]] || fail "no $module.pc in $PKG_CONFIG_PATH"
    [[ $("$pkg_config" --modversion "$module") == "$version" ]] || fail "$module.pc does not say version $version"
    flags=$("$pkg_config" --cflags --libs "$module") || fail "pkg-config --cflags --libs $module failed"
    program=$out_dir/$module-consumer
    rm -f "$program"
    echo "+ $compiler -o $program $source $flags"
    # shellcheck disable=SC2086  # the flags are words, as $(pkg-config ...) on a command line
    "$compiler" -o "$program" "$source" $flags || fail "the flags of $module.pc do not build $source"
    output=$("${launcher[@]}" "$program" 2>&1) || fail "$program failed under MPI: $output"
    echo "$output"
    grep -Fqx "$expected" <<<"$output" || fail "expected '$expected' from rank 0"
}
build_and_run wq-c "$cc" "$source_dir/consumer.c" "c: ranks 2 sum 332833500"
# gfortran writes module files where it compiles: keep them out of the source folder.
(cd "$out_dir" && build_and_run wq-fortran "$fc" "$source_dir/consumer.f90" "fortran: ranks 2 sum 333833500") || exit 1
echo "pkg_config_bindings: the C and Fortran programs built with pkg-config only and ran on 2 ranks"
