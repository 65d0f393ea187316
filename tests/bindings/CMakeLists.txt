# The C API and the Fortran module under MPI (wq_add_mpi_test: 1-4 ranks).
include(WqMpiTest)

foreach(test c_api_test c_loop_test)
  add_executable(${test} ${test}.c)
  target_link_libraries(${test} PRIVATE wq::c)
  target_compile_options(${test} PRIVATE -std=c11 -Wall -Wextra -Wpedantic $<$<BOOL:${WQ_WERROR}>:-Werror>)
endforeach()
# Every status code and bad argument.
wq_add_mpi_test(NAME c_api TARGET c_api_test RANKS 1 2 3 4 TIMEOUT 120)
# Every strategy against the serial results; below MPI_THREAD_MULTIPLE the coordinator runs inline.
wq_add_mpi_test(NAME c_loop TARGET c_loop_test RANKS 1 2 3 4 TIMEOUT 180)
wq_add_mpi_test(NAME c_loop_funneled TARGET c_loop_test RANKS 2 3 TIMEOUT 180 ARGS funneled)
wq_add_mpi_test(NAME c_loop_single TARGET c_loop_test RANKS 4 TIMEOUT 180 ARGS single)

# The Fortran module: every strategy through the loop and the map, indices, communicators, ierr.
if(WQ_FORTRAN_ENABLED)
  add_executable(fortran_api_test fortran_api_test.f90)
  target_link_libraries(fortran_api_test PRIVATE wq::fortran)
  set_target_properties(fortran_api_test PROPERTIES Fortran_MODULE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/mod)
  target_compile_options(fortran_api_test PRIVATE -Wall -Wextra $<$<BOOL:${WQ_WERROR}>:-Werror>)
  wq_add_mpi_test(NAME fortran_api TARGET fortran_api_test RANKS 1 2 3 4 TIMEOUT 180)
endif()
