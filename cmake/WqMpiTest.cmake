# wq_add_mpi_test: register one MPI program as ctest tests at several rank counts.
#
#   wq_add_mpi_test(NAME <name> TARGET <executable target> RANKS <k>...
#                   [TIMEOUT <seconds>] [THREADS <n>] [ARGS <arg>...] [ENVIRONMENT <VAR=value>...])
#
# Adds one test per rank count k, named <name>.np<k>, that runs
#   ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} k ${MPIEXEC_PREFLAGS} <flags> <exe> ${MPIEXEC_POSTFLAGS} <args>
# where <flags> are, for Open MPI, --oversubscribe --bind-to none --allow-run-as-root and
# --timeout (a backstop a little shorter than ctest's TIMEOUT, so that mpirun, not ctest, kills a
# hung job and cleans up all its ranks). Test properties:
#   PROCESSORS   min(k * n, 2): what ctest -j counts; more than the machine's 2 cores would only
#                make ctest run such a test alone anyway.
#   TIMEOUT      <seconds>, default 120.
#   ENVIRONMENT  OMP_NUM_THREADS=<n> (default 1), GTEST_COLOR=no (mpirun gives ranks a pty, so
#                GoogleTest would colour ctest's log) and the Open MPI settings of scripts/lib.sh,
#                so that a bare `ctest` works as root and in containers too; then ENVIRONMENT's.
#   LABELS       mpi and np<k>: `ctest -L mpi`, `ctest -L np4`.
# A program linked with wq::mpi_gtest_main also gets --gtest_output=xml:<report>, its cases'
# report for scripts/check-test-cases (cmake/WqTestReports.cmake).
include_guard(GLOBAL)
include(WqTestReports)

find_package(MPI REQUIRED COMPONENTS CXX)

# Launcher flags; detected once, overridable on the command line (-DWQ_MPIEXEC_FLAGS=...).
if(NOT DEFINED CACHE{WQ_MPIEXEC_FLAGS})
  execute_process(COMMAND "${MPIEXEC_EXECUTABLE}" --version OUTPUT_VARIABLE _wq_mpiexec_version
                  ERROR_VARIABLE _wq_mpiexec_version RESULT_VARIABLE _wq_mpiexec_rc)
  if(_wq_mpiexec_version MATCHES "Open MPI|OpenRTE")
    set(_wq_flags --oversubscribe --bind-to none --allow-run-as-root)
    set(_wq_open_mpi ON)
  else()
    set(_wq_flags "")
    set(_wq_open_mpi OFF)
  endif()
  set(WQ_MPIEXEC_FLAGS "${_wq_flags}" CACHE STRING "Flags wq_add_mpi_test puts before the test program")
  set(WQ_MPIEXEC_IS_OPEN_MPI ${_wq_open_mpi} CACHE BOOL "mpiexec is Open MPI's (it gets --timeout)")
  mark_as_advanced(WQ_MPIEXEC_FLAGS WQ_MPIEXEC_IS_OPEN_MPI)
endif()

# Open MPI session folders of killed tests go here instead of /tmp.
set(WQ_MPI_TMPDIR "${CMAKE_BINARY_DIR}/ompi-tmp")
file(MAKE_DIRECTORY "${WQ_MPI_TMPDIR}")
# Open MPI removes its top session folder when a job leaves it empty, and two jobs starting at once
# then race to create it: one fails with "mkdir ... File exists" (open-mpi/ompi#8510). A non-empty
# output-* file keeps the folder (scripts/lib.sh, wq_keep_ompi_session_folder, says more).
cmake_host_system_information(RESULT _wq_host QUERY HOSTNAME)
string(REGEX REPLACE "\\..*$" "" _wq_host "${_wq_host}")
execute_process(COMMAND id -u OUTPUT_VARIABLE _wq_uid OUTPUT_STRIP_TRAILING_WHITESPACE)
if(_wq_uid MATCHES "^[0-9]+$")
  file(WRITE "${WQ_MPI_TMPDIR}/ompi.${_wq_host}.${_wq_uid}/output-keep"
       "Kept so that Open MPI never removes this folder; see cmake/WqMpiTest.cmake.\n")
endif()

# Keep in step with wq_export_mpi_env in scripts/lib.sh; docs/MPI.md, "Running under MPI", says why.
set(WQ_MPI_TEST_ENVIRONMENT
    OMPI_ALLOW_RUN_AS_ROOT=1
    OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
    OMPI_MCA_rmaps_base_oversubscribe=1
    OMPI_MCA_hwloc_base_binding_policy=none
    OMPI_MCA_mpi_yield_when_idle=0
    OMPI_MCA_btl_vader_single_copy_mechanism=none
    OMPI_MCA_pml=ob1
    OMPI_MCA_ess_singleton_isolated=1
    OMPI_MCA_orte_tmpdir_base=${WQ_MPI_TMPDIR})

function(wq_add_mpi_test)
  cmake_parse_arguments(PARSE_ARGV 0 arg "" "NAME;TARGET;TIMEOUT;THREADS" "RANKS;ARGS;ENVIRONMENT")
  if(arg_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "wq_add_mpi_test: unknown arguments: ${arg_UNPARSED_ARGUMENTS}")
  endif()
  if(NOT arg_NAME OR NOT arg_TARGET OR NOT arg_RANKS)
    message(FATAL_ERROR "wq_add_mpi_test: NAME, TARGET and RANKS are required")
  endif()
  if(NOT TARGET ${arg_TARGET})
    message(FATAL_ERROR "wq_add_mpi_test(${arg_NAME}): ${arg_TARGET} is not a target")
  endif()
  if(NOT DEFINED arg_TIMEOUT)
    set(arg_TIMEOUT 120)
  endif()
  if(NOT DEFINED arg_THREADS)
    set(arg_THREADS 1)
  endif()
  foreach(value IN ITEMS ${arg_TIMEOUT} ${arg_THREADS} ${arg_RANKS})
    if(NOT value MATCHES "^[1-9][0-9]*$")
      message(FATAL_ERROR "wq_add_mpi_test(${arg_NAME}): '${value}' is not a positive integer")
    endif()
  endforeach()

  # mpirun's own timeout fires first: it reports which job timed out and kills every rank.
  math(EXPR backstop_s "${arg_TIMEOUT} - ${arg_TIMEOUT} / 10 - 1")
  set(timeout_flags "")
  if(WQ_MPIEXEC_IS_OPEN_MPI AND backstop_s GREATER 0)
    set(timeout_flags --timeout ${backstop_s} --report-state-on-timeout)
  endif()

  # A GoogleTest program (linked with our MPI main) reports its cases; other programs are one case each.
  get_target_property(libraries ${arg_TARGET} LINK_LIBRARIES)
  set(is_gtest OFF)
  if(libraries MATCHES "(^|;)(wq::)?(wq_)?mpi_gtest_main(;|$)")
    set(is_gtest ON)
  endif()

  foreach(ranks IN LISTS arg_RANKS)
    set(test_name ${arg_NAME}.np${ranks})
    set(report_flag "")
    if(is_gtest)
      set(report_flag --gtest_output=xml:${WQ_TEST_REPORT_DIR}/${test_name}/report.xml)
    endif()
    add_test(NAME ${test_name}
             COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${ranks} ${MPIEXEC_PREFLAGS} ${WQ_MPIEXEC_FLAGS}
                     ${timeout_flags} $<TARGET_FILE:${arg_TARGET}> ${MPIEXEC_POSTFLAGS} ${arg_ARGS} ${report_flag})
    math(EXPR processors "${ranks} * ${arg_THREADS}")
    if(processors GREATER 2)
      set(processors 2)
    endif()
    set_tests_properties(
      ${test_name}
      PROPERTIES PROCESSORS ${processors}
                 TIMEOUT ${arg_TIMEOUT}
                 LABELS "mpi;np${ranks}"
                 ENVIRONMENT "OMP_NUM_THREADS=${arg_THREADS};GTEST_COLOR=no;${WQ_MPI_TEST_ENVIRONMENT};${arg_ENVIRONMENT}")
  endforeach()
endfunction()
