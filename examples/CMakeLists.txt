# Other embarrassingly parallel programs on libwq. Each has a --check mode that recomputes the
# answer serially on rank 0 and exits non-zero if the distributed one differs; tests/ runs them.
find_package(Boost 1.74 REQUIRED COMPONENTS mpi program_options)

add_executable(wq_mandelbrot mandelbrot/mandelbrot.cpp)
target_link_libraries(wq_mandelbrot PRIVATE wq::wq Boost::program_options wq_warnings)

add_executable(wq_sweep sweep/sweep.cpp)
target_link_libraries(wq_sweep PRIVATE wq::wq Boost::program_options wq_warnings)

add_executable(wq_time_steps time_steps/time_steps.cpp)
target_link_libraries(wq_time_steps PRIVATE wq::wq Boost::program_options wq_warnings)
if(TARGET wq_sim)  # strategy auto simulates with wq::sim where SimGrid was found
  target_link_libraries(wq_time_steps PRIVATE wq::sim)
  target_compile_definitions(wq_time_steps PRIVATE WQ_EXAMPLE_WITH_SIM=1)
endif()

if(WQ_BUILD_TESTS)
  include(WqMpiTest)
  wq_add_mpi_test(NAME example_mandelbrot TARGET wq_mandelbrot RANKS 1 2 3 4 TIMEOUT 120
                  ARGS --width 301 --height 199 --check)
  wq_add_mpi_test(NAME example_mandelbrot_gss TARGET wq_mandelbrot RANKS 3 TIMEOUT 120
                  ARGS --width 301 --height 199 --strategy master_worker --chunk gss --check)
  wq_add_mpi_test(NAME example_sweep TARGET wq_sweep RANKS 1 2 3 4 TIMEOUT 120 ARGS --points 2000 --check)
  wq_add_mpi_test(NAME example_time_steps_auto TARGET wq_time_steps RANKS 1 3 TIMEOUT 120
                  ARGS --cells 300 --steps 3 --strategy auto --check)
  wq_add_mpi_test(NAME example_time_steps_awf TARGET wq_time_steps RANKS 2 TIMEOUT 120
                  ARGS --cells 300 --steps 3 --chunk awf --check)
  wq_add_mpi_test(NAME example_sweep_cyclic TARGET wq_sweep RANKS 2 TIMEOUT 120
                  ARGS --points 2000 --strategy static_cyclic --check)
  # Below MPI_THREAD_MULTIPLE the coordinator runs inline on rank 0's thread; or rank 0 only coordinates.
  wq_add_mpi_test(NAME example_mandelbrot_funneled TARGET wq_mandelbrot RANKS 1 3 TIMEOUT 120
                  ARGS --width 301 --height 199 --threading funneled --check)
  wq_add_mpi_test(NAME example_sweep_single TARGET wq_sweep RANKS 2 4 TIMEOUT 120
                  ARGS --points 2000 --threading single --strategy work_stealing --check)
  wq_add_mpi_test(NAME example_sweep_dedicated TARGET wq_sweep RANKS 2 3 TIMEOUT 120
                  ARGS --points 2000 --coordinator dedicated --strategy adaptive --check)
  # The SLURM job scripts of examples/slurm, outside SLURM and under a faked srun (3 local ranks).
  if(WQ_BUILD_PATHTRACER)
    add_test(NAME example_slurm_scripts
             COMMAND bash ${PROJECT_SOURCE_DIR}/tests/support/slurm_scripts.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}
                     ${MPIEXEC_EXECUTABLE} ${MPIEXEC_PREFLAGS} ${WQ_MPIEXEC_FLAGS})
    set_tests_properties(example_slurm_scripts PROPERTIES TIMEOUT 300 PROCESSORS 2 LABELS "mpi;np3"
                         ENVIRONMENT "${WQ_MPI_TEST_ENVIRONMENT}")
  endif()
endif()
