# The Python module's tests (test_wq.py), under pytest on every rank at once, at 1-4 ranks: python.np<k>.
# Rank 0 writes the cases' junit report (conftest.py) for scripts/check-test-cases.
# The command and environment are wq_add_mpi_test's (cmake/WqMpiTest.cmake), whose TARGET must be an
# executable target; here the program is the interpreter the module was built for.
set(wq_python_timeout_s 300)
math(EXPR wq_python_backstop_s "${wq_python_timeout_s} - ${wq_python_timeout_s} / 10 - 1")
set(wq_python_timeout_flags "")
if(WQ_MPIEXEC_IS_OPEN_MPI)
  set(wq_python_timeout_flags --timeout ${wq_python_backstop_s} --report-state-on-timeout)
endif()
foreach(ranks 1 2 3 4)
  add_test(NAME python.np${ranks}
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${ranks} ${MPIEXEC_PREFLAGS} ${WQ_MPIEXEC_FLAGS}
                   ${wq_python_timeout_flags} ${Python_EXECUTABLE} ${MPIEXEC_POSTFLAGS}
                   -m pytest -q --color=no -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}
                   --junitxml=${WQ_TEST_REPORT_DIR}/python.np${ranks}/report.xml -o junit_family=xunit2)
  set(processors ${ranks})
  if(processors GREATER 2)
    set(processors 2)
  endif()
  # No bytecode or pytest cache written into the source tree, by four ranks at once.
  set_tests_properties(
    python.np${ranks}
    PROPERTIES PROCESSORS ${processors}
               TIMEOUT ${wq_python_timeout_s}
               LABELS "mpi;np${ranks};python"
               ENVIRONMENT "OMP_NUM_THREADS=1;PYTHONDONTWRITEBYTECODE=1;PYTHONPATH=$<TARGET_FILE_DIR:wq_python>;${WQ_MPI_TEST_ENVIRONMENT}")
endforeach()

# Ctrl-C at the terminal (SIGINT to the launcher) ends a job whose rank 0 only waits
# (ctrl_c_ends_the_job.sh).
add_test(NAME python.ctrl_c_ends_the_job
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/ctrl_c_ends_the_job.sh ${Python_EXECUTABLE} $<TARGET_FILE_DIR:wq_python>
                 -- ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 ${MPIEXEC_PREFLAGS} ${WQ_MPIEXEC_FLAGS})
set_tests_properties(python.ctrl_c_ends_the_job PROPERTIES PROCESSORS 2 TIMEOUT 120 LABELS "mpi;np2;python"
                     ENVIRONMENT "OMP_NUM_THREADS=1;PYTHONDONTWRITEBYTECODE=1;${WQ_MPI_TEST_ENVIRONMENT}")
