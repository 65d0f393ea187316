# Other embarrassingly parallel programs on libwq. Each has a --check mode that recomputes the
# answer serially on rank 0 and exits non-zero if the distributed one differs; tests/ runs them.
find_package(Boost 1.74 REQUIRED COMPONENTS mpi program_options)

add_executable(wq_mandelbrot mandelbrot/mandelbrot.cpp)
target_link_libraries(wq_mandelbrot PRIVATE wq::wq Boost::program_options wq_warnings)

add_executable(wq_sweep sweep/sweep.cpp)
target_link_libraries(wq_sweep PRIVATE wq::wq Boost::program_options wq_warnings)

# The same Mandelbrot image from C, through <wq/wq.h> (bindings/c).
add_executable(wq_mandelbrot_c mandelbrot/mandelbrot.c)
target_link_libraries(wq_mandelbrot_c PRIVATE wq::c)
target_compile_options(wq_mandelbrot_c PRIVATE -std=c11 -Wall -Wextra -Wpedantic $<$<BOOL:${WQ_WERROR}>:-Werror>)

# Fortran, through the module wq (bindings/fortran), when a Fortran compiler is found.
if(WQ_FORTRAN_ENABLED)
  # The examples' command line (one object library, so that its module is compiled once).
  add_library(wq_example_flags OBJECT fortran/example_flags.f90)
  target_link_libraries(wq_example_flags PUBLIC wq::fortran)
  set_target_properties(wq_example_flags PROPERTIES Fortran_MODULE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/fortran-mod)
  target_include_directories(wq_example_flags PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/fortran-mod)
  add_executable(wq_quadrature_f fortran/quadrature.f90)
  add_executable(wq_skewed_loop_f fortran/skewed_loop.f90)
  foreach(example wq_quadrature_f wq_skewed_loop_f)
    target_link_libraries(${example} PRIVATE wq_example_flags wq::fortran)
    set_target_properties(${example} PROPERTIES Fortran_MODULE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/fortran-mod/${example})
    target_compile_options(${example} PRIVATE -Wall -Wextra $<$<BOOL:${WQ_WERROR}>:-Werror>)
  endforeach()
endif()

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
  # The C and Fortran examples with every strategy (tests/bindings/every_strategy.sh), each against
  # its serial result; the C Mandelbrot's image is the C++ one's, byte for byte.
  set(wq_examples_launcher ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} RANKS ${MPIEXEC_PREFLAGS}
                           ${WQ_MPIEXEC_FLAGS})
  if(WQ_MPIEXEC_IS_OPEN_MPI)
    list(APPEND wq_examples_launcher --timeout 100)
  endif()
  function(wq_every_strategy_test name reference program ranks)
    foreach(k ${ranks})
      string(REPLACE RANKS ${k} launcher "${wq_examples_launcher}")
      add_test(NAME ${name}.np${k}
               COMMAND bash ${PROJECT_SOURCE_DIR}/tests/bindings/every_strategy.sh
                       ${CMAKE_CURRENT_BINARY_DIR}/${name}.np${k} ${reference} -- ${launcher} -- ${program} ${ARGN})
      set_tests_properties(${name}.np${k} PROPERTIES TIMEOUT 300 LABELS "mpi;np${k}"
                           ENVIRONMENT "OMP_NUM_THREADS=1;${WQ_MPI_TEST_ENVIRONMENT}")
      set(processors 2)
      if(k LESS 2)
        set(processors ${k})
      endif()
      set_tests_properties(${name}.np${k} PROPERTIES PROCESSORS ${processors})
    endforeach()
  endfunction()
  wq_every_strategy_test(example_mandelbrot_c $<TARGET_FILE:wq_mandelbrot> $<TARGET_FILE:wq_mandelbrot_c> "2;3"
                         --width 161 --height 97 --max-iter 500)
  wq_add_mpi_test(NAME example_mandelbrot_c_default TARGET wq_mandelbrot_c RANKS 1 4 TIMEOUT 120
                  ARGS --width 161 --height 97 --max-iter 500 --check)
  wq_add_mpi_test(NAME example_mandelbrot_c_single TARGET wq_mandelbrot_c RANKS 3 TIMEOUT 120
                  ARGS --width 161 --height 97 --threading single --coordinator inline --check)
  if(WQ_FORTRAN_ENABLED)
    # Every strategy through the Fortran module at 1-4 ranks is tests/bindings' fortran_api test.
    wq_add_mpi_test(NAME example_quadrature_f TARGET wq_quadrature_f RANKS 1 2 3 4 TIMEOUT 120
                    ARGS --points 500 --check)
    wq_add_mpi_test(NAME example_quadrature_f_funneled TARGET wq_quadrature_f RANKS 3 TIMEOUT 120
                    ARGS --points 500 --threading funneled --strategy work_stealing --check)
    wq_every_strategy_test(example_skewed_loop_f - $<TARGET_FILE:wq_skewed_loop_f> "2" --items 400 --mean-us 20)
    wq_add_mpi_test(NAME example_skewed_loop_f_base0 TARGET wq_skewed_loop_f RANKS 3 TIMEOUT 120
                    ARGS --items 400 --mean-us 20 --base 0 --chunk fac2 --check)
  endif()
  # The SLURM job scripts of examples/slurm, outside SLURM and under a faked srun (3 local ranks).
  if(WQ_BUILD_PATHTRACER)
    add_test(NAME example_slurm_scripts
             COMMAND bash ${PROJECT_SOURCE_DIR}/tests/support/slurm_scripts.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}
                     ${MPIEXEC_EXECUTABLE} ${MPIEXEC_PREFLAGS} ${WQ_MPIEXEC_FLAGS})
    set_tests_properties(example_slurm_scripts PROPERTIES TIMEOUT 300 PROCESSORS 2 LABELS "mpi;np3"
                         ENVIRONMENT "${WQ_MPI_TEST_ENVIRONMENT}")
    # wq-run --restarts: kill -9 of a rank mid-render under mpirun and a faked srun ends in the serial
    # checksum (kill); stand-in programs for what is retried and what is not (failing); bad options (usage).
    foreach(part usage failing kill)
      add_test(NAME example_slurm_restarts.${part}
               COMMAND bash ${PROJECT_SOURCE_DIR}/tests/support/wq_run_restarts.sh ${part} ${PROJECT_SOURCE_DIR}
                       ${CMAKE_BINARY_DIR} ${MPIEXEC_EXECUTABLE} ${MPIEXEC_PREFLAGS} ${WQ_MPIEXEC_FLAGS})
      set_tests_properties(example_slurm_restarts.${part} PROPERTIES TIMEOUT 120 PROCESSORS 2 LABELS "mpi;np2"
                           ENVIRONMENT "${WQ_MPI_TEST_ENVIRONMENT}")
    endforeach()
  endif()
endif()
