# shellcheck shell=bash
# Shared logic of scripts/demo, scripts/test, scripts/lint and scripts/fuzz. Source it, do not run it.
#
# Provides: the Debian package list (the only place it is written down), the install step, the
# CMake configure/build steps and the Open MPI environment for running as root, oversubscribed and
# inside containers.

if [[ "${BASH_SOURCE[0]}" == "$0" ]]; then
    echo "scripts/lib.sh is meant to be sourced, not run" >&2
    exit 2
fi

WQ_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WQ_BUILD_DIR="${WQ_BUILD_DIR:-$WQ_ROOT/build}"
# Parallel build jobs; CMAKE_BUILD_PARALLEL_LEVEL is CMake's own knob, honour it first.
WQ_JOBS="${WQ_JOBS:-${CMAKE_BUILD_PARALLEL_LEVEL:-$(nproc)}}"

# Everything the build, the tests, the demo and the benchmark plots need, on Debian 12.
# README.md's "Dependencies" table explains each one; keep the two in step.
# shellcheck disable=SC2034  # used by the scripts that source this file
WQ_PACKAGES=(
    cmake
    ninja-build
    g++
    libboost-mpi-dev
    libboost-serialization-dev
    libboost-program-options-dev
    openmpi-bin
    libopenmpi-dev
    librandom123-dev
    libxxhash-dev
    libpng-dev
    nlohmann-json3-dev
    parallel
    libtinyobjloader-dev
    libgtest-dev
    libgmock-dev
    libbenchmark-dev
    pkg-config
    python3
    python3-matplotlib
    python3-dev
    pybind11-dev
    python3-mpi4py
    python3-pytest
    python3-numpy
    procps
    ffmpeg
    libsimgrid-dev
    libboost-context-dev
    gfortran
)
# Only scripts/lint needs these.
# shellcheck disable=SC2034
WQ_LINT_PACKAGES=(clang-tidy clang-format)
# Only scripts/fuzz needs these: clang 14 with libFuzzer, and the LLVM OpenMP runtime that clang
# builds the path tracer against.
# shellcheck disable=SC2034
WQ_FUZZ_PACKAGES=(clang-14 libfuzzer-14-dev libomp-14-dev)
# Only scripts/test-cluster needs these: network namespaces, veth links, tbf caps (ip, tc), and
# hostnames of their own (unshare).
# shellcheck disable=SC2034
WQ_CLUSTER_PACKAGES=(iproute2 util-linux)
# Only scripts/test-under-load needs this: the CPU hogs beside the suite.
# shellcheck disable=SC2034
WQ_LOAD_PACKAGES=(stress-ng)

wq_log() { printf '==> %s\n' "$*" >&2; }
wq_die() {
    printf 'error: %s\n' "$*" >&2
    exit 1
}

# Prints the packages among "$@" that are not installed, one a line.
wq_missing_packages() {
    local -A installed=()
    local pkg status
    # One dpkg-query for all: names it does not know go to stderr and are simply not listed.
    while IFS=$'\t' read -r pkg status; do
        [[ "$status" == "install ok installed" ]] && installed["$pkg"]=1
    done < <(dpkg-query -W -f='${Package}\t${Status}\n' "$@" 2>/dev/null || true)
    for pkg in "$@"; do
        [[ -n "${installed[$pkg]:-}" ]] || printf '%s\n' "$pkg"
    done
}

# Installs the packages among "$@" that are missing; does nothing when all are there.
# WQ_SKIP_INSTALL=1 skips the step (dependencies provided some other way).
wq_ensure_packages() {
    if [[ "${WQ_SKIP_INSTALL:-0}" == 1 ]]; then
        wq_log "WQ_SKIP_INSTALL=1: not checking Debian packages"
        return 0
    fi
    if ! command -v dpkg-query >/dev/null 2>&1 || ! command -v apt-get >/dev/null 2>&1; then
        wq_log "not a Debian-like system: not installing packages; CMake will tell what is missing"
        return 0
    fi
    local missing
    mapfile -t missing < <(wq_missing_packages "$@")
    if ((${#missing[@]} == 0)); then
        return 0
    fi
    wq_log "installing missing Debian packages: ${missing[*]}"
    local -a sudo=()
    if ((EUID != 0)); then
        if command -v sudo >/dev/null 2>&1; then
            sudo=(sudo)
        else
            {
                echo "error: missing Debian packages and not root (and no sudo). Install them with:"
                echo "  apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends ${missing[*]}"
            } >&2
            exit 1
        fi
    fi
    "${sudo[@]}" apt-get update ||
        wq_die "apt-get update failed"
    "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive \
        apt-get install -y --no-install-recommends "${missing[@]}" </dev/null ||
        wq_die "apt-get install failed for: ${missing[*]}"
    mapfile -t missing < <(wq_missing_packages "$@")
    ((${#missing[@]} == 0)) || wq_die "still missing after apt-get install: ${missing[*]}"
}

# Open MPI settings, exported so that mpirun started by us, by ctest or by a user's shell that
# sourced this file all see them. A value already in the environment wins. Why each one:
# docs/MPI.md, "Running under MPI".
wq_export_mpi_env() {
    export OMPI_ALLOW_RUN_AS_ROOT="${OMPI_ALLOW_RUN_AS_ROOT:-1}"
    export OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="${OMPI_ALLOW_RUN_AS_ROOT_CONFIRM:-1}"
    export OMPI_MCA_rmaps_base_oversubscribe="${OMPI_MCA_rmaps_base_oversubscribe:-1}"
    export OMPI_MCA_hwloc_base_binding_policy="${OMPI_MCA_hwloc_base_binding_policy:-none}"
    # No sched_yield in every idle MPI call when oversubscribed: libwq sleeps instead (docs/MPI.md).
    export OMPI_MCA_mpi_yield_when_idle="${OMPI_MCA_mpi_yield_when_idle:-0}"
    export OMPI_MCA_btl_vader_single_copy_mechanism="${OMPI_MCA_btl_vader_single_copy_mechanism:-none}"
    # ob1 instead of probing ucx/cm: MPI_Init 0.5 s -> 0.27 s per start here.
    export OMPI_MCA_pml="${OMPI_MCA_pml:-ob1}"
    # A program started without mpirun (a singleton) forks no orted daemon: 0.35 s -> 0.15 s per start.
    export OMPI_MCA_ess_singleton_isolated="${OMPI_MCA_ess_singleton_isolated:-1}"
    # Session folders of killed jobs land in build/ instead of littering /tmp.
    export OMPI_MCA_orte_tmpdir_base="${OMPI_MCA_orte_tmpdir_base:-$WQ_BUILD_DIR/ompi-tmp}"
    mkdir -p "$OMPI_MCA_orte_tmpdir_base"
    wq_keep_ompi_session_folder "$OMPI_MCA_orte_tmpdir_base"
}

# Open MPI removes its top session folder (ompi.<host>.<uid>) when a job ends and leaves it empty,
# and two jobs starting at the same instant then race to create it again: the loser stops in
# orte_init with "A call to mkdir was unable to create the desired directory ... File exists"
# (open-mpi/ompi#8510; seen here with ctest -j2). A non-empty file whose name starts with output- is
# one Open MPI keeps, and the folder with it. cmake/WqMpiTest.cmake does the same for a bare ctest.
wq_keep_ompi_session_folder() {
    local host
    host="$(hostname)"
    local top="$1/ompi.${host%%.*}.$(id -u)"
    mkdir -p "$top"
    if [[ ! -s "$top/output-keep" ]]; then
        echo "Kept so that Open MPI never removes this folder; see scripts/lib.sh." >"$top/output-keep"
    fi
}

# Configures build/ (Release, Ninja for a new build folder) with extra CMake arguments "$@".
wq_configure() {
    local -a generator=()
    # An existing build folder keeps its generator: passing another one would be an error.
    if [[ ! -f "$WQ_BUILD_DIR/CMakeCache.txt" ]]; then
        generator=(-G Ninja)
    fi
    wq_log "configuring $WQ_BUILD_DIR"
    cmake -S "$WQ_ROOT" -B "$WQ_BUILD_DIR" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release "$@"
}

# Builds the given targets (all when none) with WQ_JOBS parallel jobs.
wq_build() {
    local -a targets=()
    if (($# > 0)); then
        targets=(--target "$@")
    fi
    wq_log "building ${*:-all} with $WQ_JOBS jobs"
    cmake --build "$WQ_BUILD_DIR" --parallel "$WQ_JOBS" "${targets[@]}"
}

# The reports of one ctest run in $WQ_BUILD_DIR/test-reports (cmake/WqTestReports.cmake): each
# GoogleTest program's and pytest run's own, ctest's junit report beside them (ctest.xml, which
# scripts/check-test-cases reads), and the ctest arguments that selected the run's tests
# ("selection": empty for a whole suite).

# Removes the last run's reports, so that no stale report counts for a case that did not run, records
# the ctest arguments "$@" of the coming run, and sets WQ_TEST_JUNIT, the file for ctest --output-junit.
wq_clear_test_reports() {
    local reports="$WQ_BUILD_DIR/test-reports"
    rm -rf "$reports"
    mkdir -p "$reports"
    printf '%s\n' "$*" >"$reports/selection"
    # shellcheck disable=SC2034  # read by the scripts that source this file
    WQ_TEST_JUNIT="$reports/ctest.xml"
}

# Checks the cases of the last ctest run in $WQ_BUILD_DIR against pass $1's set in tests/test-cases
# (scripts/check-test-cases says what fails). Further arguments are the run's ctest arguments: with
# any, only the cases that ran are checked.
wq_check_test_cases() {
    local pass="$1"
    shift
    local -a partial=()
    if (($# > 0)); then
        partial=(--partial)
    fi
    "$WQ_ROOT/scripts/check-test-cases" check "$pass" "$WQ_BUILD_DIR" "${partial[@]}"
}
