# wq-farm's black-box tests (farm_test.py): each case runs the program under mpirun on small task
# files of `true`, `echo` and short sleeps, at the rank counts that matter for it. Open MPI's mpirun
# waits odls_base_sigkill_timeout (1 s, and ~2 s in all) before it ends a job whose ranks exit
# non-zero, as most cases here do on purpose; 0 keeps the exit status and saves that wait.
find_package(Python3 REQUIRED COMPONENTS Interpreter)

function(wq_add_farm_test case)
  foreach(ranks IN LISTS ARGN)
    set(name farm.${case}.np${ranks})
    set(flags "")
    foreach(flag IN LISTS WQ_MPIEXEC_FLAGS)
      list(APPEND flags --mpiexec-flag=${flag})
    endforeach()
    add_test(NAME ${name}
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/farm_test.py --farm $<TARGET_FILE:wq-farm>
                     --mpiexec ${MPIEXEC_EXECUTABLE} ${flags} --ranks ${ranks} ${case})
    if(ranks GREATER 2)
      set(processors 2)
    else()
      set(processors ${ranks})
    endif()
    set(labels mpi farm np${ranks})
    if(case STREQUAL "strategies")
      # 13 jobs of 30 `echo`s: libwq's strategies run instrumented in its own suites; here they would
      # only add half a minute of mpirun start-ups to the sanitizer pass
      list(APPEND labels unsanitized_only)
    endif()
    set_tests_properties(${name} PROPERTIES PROCESSORS ${processors} TIMEOUT 120 LABELS "${labels}"
                                            ENVIRONMENT "OMP_NUM_THREADS=1;${WQ_MPI_TEST_ENVIRONMENT};OMPI_MCA_odls_base_sigkill_timeout=0")
  endforeach()
endfunction()

wq_add_farm_test(grouping 1 2 3)        # output grouped per task, never interleaved
wq_add_farm_test(keep_order 1 3)        # --keep-order
wq_add_farm_test(slots_balance 1 2)     # a slot busy with a long task holds up nothing
wq_add_farm_test(output_dir 2)          # --output-dir DIR/<id>.out, .err
wq_add_farm_test(environment 1 2 3)     # comments, blank lines, WQ_* variables, stdin
wq_add_farm_test(template 1)            # --template {} {#}
wq_add_farm_test(joblog 1 3)            # GNU parallel's columns, flushed as tasks finish
wq_add_farm_test(exit_status 2)         # 0, failures, 101, 127
wq_add_farm_test(retries 1 2 3)         # --retries, on another rank
wq_add_farm_test(timeout 1 3)           # --timeout kills the whole process group
wq_add_farm_test(halt 2 3)              # --halt now / soon
wq_add_farm_test(resume_sigterm 1 3)    # SIGTERM, then --resume
wq_add_farm_test(resume_sigkill 2 3)    # SIGKILL at half, then --resume: exactly once
wq_add_farm_test(resume_edited 2)       # an edited task file, --resume-failed, another file's log
wq_add_farm_test(bad_input 3)           # one sentence, exit 2 on every rank, no task run
wq_add_farm_test(strategies 2)          # every strategy and chunk policy
wq_add_farm_test(speculate 2)           # --speculate: one joblog line per task
wq_add_farm_test(progress 1)            # the progress line
wq_add_farm_test(help 1)                # --help
wq_add_farm_test(sbatch 2)             # examples/slurm/farm.sbatch, outside SLURM and under a faked srun
