# wq_mpi_gtest_main: main() for GoogleTest programs run under mpirun (see mpi_gtest_main.cpp), and
# wq_test_support.hpp. Link it instead of GTest::gtest_main:
#   target_link_libraries(foo_test PRIVATE wq::mpi_gtest_main)
#   wq_add_mpi_test(NAME foo TARGET foo_test RANKS 1 2 3 4)
find_package(MPI REQUIRED COMPONENTS CXX)
find_package(Boost 1.74 REQUIRED COMPONENTS mpi serialization)
find_package(GTest REQUIRED)

add_library(wq_mpi_gtest_main STATIC mpi_gtest_main.cpp)
add_library(wq::mpi_gtest_main ALIAS wq_mpi_gtest_main)
target_include_directories(wq_mpi_gtest_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(wq_mpi_gtest_main PUBLIC GTest::gtest Boost::mpi Boost::serialization MPI::MPI_CXX)
if(TARGET wq_warnings)
  target_link_libraries(wq_mpi_gtest_main PRIVATE wq_warnings)
endif()

add_executable(mpi_main_selftest mpi_main_selftest.cpp)
target_link_libraries(mpi_main_selftest PRIVATE wq_mpi_gtest_main)
if(TARGET wq_warnings)
  target_link_libraries(mpi_main_selftest PRIVATE wq_warnings)
endif()
wq_add_mpi_test(NAME mpi_main_selftest TARGET mpi_main_selftest RANKS 1 2 3 4 TIMEOUT 60)

# wq::test_inprocess: observed_transport.hpp, for in-process tests that force an order of events.
add_library(wq_test_inprocess INTERFACE)
add_library(wq::test_inprocess ALIAS wq_test_inprocess)
target_include_directories(wq_test_inprocess INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(wq_test_inprocess INTERFACE wq::wq)

# A test that fails on one rank only fails every rank, and rank 0 shows the failing rank's message.
set(timeout_flags "")
if(WQ_MPIEXEC_IS_OPEN_MPI)
  set(timeout_flags --timeout 50)  # ends a hung job before ctest's 60 s do
endif()
foreach(ranks 2 3)
  math(EXPR last "${ranks} - 1")
  foreach(failing last 0)
    if(failing STREQUAL "last")
      set(failed_on ${last})
      set(test_name DISABLED_fails_on_the_last_rank_only)
      set(message "planted failure on the last rank")
    else()
      set(failed_on 0)
      set(test_name DISABLED_fails_on_rank_0_only)
      set(message "planted failure on rank 0")
    endif()
    add_test(NAME mpi_main_fails_everywhere_${failing}.np${ranks}
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/expect_every_rank_fails.sh ${ranks} ${failed_on} "${message}"
                     -- ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${ranks} ${MPIEXEC_PREFLAGS} ${WQ_MPIEXEC_FLAGS}
                        ${timeout_flags}
                     -- $<TARGET_FILE:mpi_main_selftest> --gtest_also_run_disabled_tests
                        --gtest_filter=MpiMainTest.${test_name})
    set_tests_properties(mpi_main_fails_everywhere_${failing}.np${ranks}
                         PROPERTIES TIMEOUT 60 PROCESSORS 2 LABELS "mpi;np${ranks}"
                                    ENVIRONMENT "GTEST_COLOR=no;${WQ_MPI_TEST_ENVIRONMENT}")
  endforeach()
endforeach()

# A run in which no case runs fails, with a sentence saying so (a filter that matches nothing stands
# for a program whose cases were all deleted or disabled).
add_test(NAME mpi_main_no_case_fails
         COMMAND sh -c "out=$(\"$@\" 2>&1); status=$?; echo \"$out\"; test $status -ne 0 && echo \"$out\" | grep -q 'no test ran'"
                 sh ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 ${MPIEXEC_PREFLAGS} ${WQ_MPIEXEC_FLAGS} ${timeout_flags}
                 $<TARGET_FILE:mpi_main_selftest> --gtest_filter=NoSuchSuite.*)
set_tests_properties(mpi_main_no_case_fails PROPERTIES TIMEOUT 60 PROCESSORS 2 LABELS "mpi;np2"
                                                       ENVIRONMENT "GTEST_COLOR=no;${WQ_MPI_TEST_ENVIRONMENT}")

# The suite's own checkers on fixtures: scripts/check-test-cases names a deleted, a skipped and a
# disabled case and a program that ran none; scripts/check-figures a missing script and an image with
# no producer.
add_test(NAME check_test_cases_test
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_test_cases_test.sh ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/check_test_cases_fixture)
set_tests_properties(check_test_cases_test PROPERTIES TIMEOUT 120)
