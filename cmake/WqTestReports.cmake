# Where every GoogleTest program and pytest run of the suite writes its own report of the cases it
# ran, for scripts/check-test-cases: the floor of test cases (tests/test-cases) is counted from
# these, not from ctest's entries, so that a case renamed DISABLED_, skipped, or deleted from a
# program that ctest runs as one entry is seen by name.
#
#   wq_discover_gtests(<target> [gtest_discover_tests arguments...])
#
# gtest_discover_tests with XML_OUTPUT_DIR: each discovered case writes
# ${WQ_TEST_REPORT_DIR}/<target>/<suite>.<case>.xml. Use it instead of gtest_discover_tests: a
# discovered case without a report fails the check, with a sentence saying so. The target also
# builds with wq_label_<label> for the LABELS among its PROPERTIES (cmake/WqTestLabels.cmake).
#
# wq_add_mpi_test (cmake/WqMpiTest.cmake) and tests/python/CMakeLists.txt write
# ${WQ_TEST_REPORT_DIR}/<ctest name>/report.xml (rank 0's; the ranks agree on every outcome).
include_guard(GLOBAL)
include(GoogleTest)
include(WqTestLabels)

# A cache entry: the first include may happen in a folder whose scope later folders do not see.
set(WQ_TEST_REPORT_DIR "${CMAKE_BINARY_DIR}/test-reports" CACHE INTERNAL "Where the tests write their reports")

function(wq_discover_gtests target)
  gtest_discover_tests(${target} ${ARGN} XML_OUTPUT_DIR "${WQ_TEST_REPORT_DIR}/${target}")
  # The target builds with its labels' wq_label_<label> (cmake/WqTestLabels.cmake). GoogleTest's
  # PROPERTIES are name-value pairs; LABELS takes one label there (a list would split into pairs).
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "PROPERTIES")
  list(FIND arg_PROPERTIES LABELS at)
  if(at GREATER -1)
    math(EXPR at "${at} + 1")
    list(GET arg_PROPERTIES ${at} label)
    wq_label_targets(${label} ${target})
  endif()
endfunction()
