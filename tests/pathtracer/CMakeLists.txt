# Unit and program tests of the path tracer (no MPI).
find_package(PNG REQUIRED)

function(pt_add_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE pt::pt GTest::gtest_main $<BUILD_INTERFACE:wq_warnings> ${ARGN})
  wq_discover_gtests(${name} TEST_PREFIX "pt." PROPERTIES LABELS pathtracer)
endfunction()

pt_add_test(geometry_test)
# Triangles, cylinders, the BVH and OBJ meshes.
pt_add_test(shapes_test)
pt_add_test(optics_test)
pt_add_test(trig_test)
pt_add_test(sampler_test)
pt_add_test(integrator_test)
pt_add_test(packet_integrator_test)
pt_add_test(light_sampling_test)
# NEE against plain path tracing over a whole image: about a minute on two cores, hence OpenMP (the
# result does not depend on the thread count) and a long timeout.
find_package(OpenMP REQUIRED COMPONENTS CXX)
add_executable(nee_integrator_test nee_integrator_test.cpp)
target_link_libraries(nee_integrator_test PRIVATE pt::pt GTest::gtest_main OpenMP::OpenMP_CXX
                                                  $<BUILD_INTERFACE:wq_warnings>)
wq_discover_gtests(nee_integrator_test TEST_PREFIX "pt." PROPERTIES LABELS pathtracer PROCESSORS 2 TIMEOUT 600)
pt_add_test(render_test)
pt_add_test(checksum_test)
# Rows at the output's precision with their digests, and rank 0's image from them (pathtracer/app).
pt_add_test(row_codec_test pt_wq)
pt_add_test(image_io_test PNG::PNG)
pt_add_test(cli_test)
# The program test spawns the real binary.
target_compile_definitions(cli_test PRIVATE PATHTRACER_EXE="$<TARGET_FILE:pathtracer>")
add_dependencies(cli_test pathtracer)

# Scene files: the shipped scenes (pinned checksums, both kernels), the loader's errors, and the
# program given good and bad files (bad_scenes/), alone and under mpirun.
set(PT_SCENE_DIRS PT_SCENES_DIR="${PROJECT_SOURCE_DIR}/pathtracer/scenes"
                  PT_BAD_SCENES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/bad_scenes")
pt_add_test(scene_file_test)
target_compile_definitions(packet_integrator_test PRIVATE ${PT_SCENE_DIRS})  # shapes.json
target_compile_definitions(scene_file_test PRIVATE ${PT_SCENE_DIRS})
# Animation in the core: sine motions, the frame in the random numbers, scene files with motion.
pt_add_test(motion_test)
target_compile_definitions(motion_test PRIVATE ${PT_SCENE_DIRS})
pt_add_test(scene_cli_test)
target_compile_definitions(scene_cli_test PRIVATE ${PT_SCENE_DIRS} PATHTRACER_EXE="$<TARGET_FILE:pathtracer>"
                                                  MPIEXEC_EXE="${MPIEXEC_EXECUTABLE}")
add_dependencies(scene_cli_test pathtracer)

# Not built instrumented (WQ_SANITIZE), as no test of theirs runs there, which saves the sanitizer
# pass their compile time: the MPI renders (12 runs of 7-9 s each uninstrumented; every scene, 2
# strategies x 2 integrators) would take longer instrumented than all the rest, and a worker's
# resident memory (worker_memory_test, below) is what AddressSanitizer inflates by design. The code
# they drive runs instrumented in smaller tests (scripts/test-sanitizers says which).
if(NOT WQ_SANITIZE)
# Bit-identical images over MPI, for every strategy, chunk policy, rank and thread count.
add_executable(mpi_render_test mpi_render_test.cpp)
target_link_libraries(mpi_render_test PRIVATE pt_wq wq::mpi_gtest_main $<BUILD_INTERFACE:wq_warnings>)
wq_add_mpi_test(NAME pt.mpi_render TARGET mpi_render_test RANKS 1 2 3 4 TIMEOUT 300)
# Below MPI_THREAD_MULTIPLE libwq coordinates on rank 0's thread, between its rows.
wq_add_mpi_test(NAME pt.mpi_render_funneled TARGET mpi_render_test RANKS 1 2 3 4 TIMEOUT 300
                ARGS --mpi-threading=funneled)
wq_add_mpi_test(NAME pt.mpi_render_single TARGET mpi_render_test RANKS 1 2 3 4 TIMEOUT 300
                ARGS --mpi-threading=single)

# Every shipped scene over MPI with work_stealing and adaptive, against its serial render.
add_executable(mpi_scene_test mpi_scene_test.cpp)
target_link_libraries(mpi_scene_test PRIVATE pt_wq wq::mpi_gtest_main $<BUILD_INTERFACE:wq_warnings>)
target_compile_definitions(mpi_scene_test PRIVATE ${PT_SCENE_DIRS})
wq_add_mpi_test(NAME pt.mpi_scenes TARGET mpi_scene_test RANKS 1 2 3 4 TIMEOUT 300)
endif()

# The program under mpirun: bad input and mismatched ranks (spawns mpiexec itself).
pt_add_test(mpi_cli_test)
target_compile_definitions(mpi_cli_test PRIVATE PATHTRACER_EXE="$<TARGET_FILE:pathtracer>"
                                                MPIEXEC_EXE="${MPIEXEC_EXECUTABLE}")
add_dependencies(mpi_cli_test pathtracer)

# Observability through the program, alone and under mpirun: --trace, --costs, progress on stderr.
find_package(nlohmann_json 3 REQUIRED)
pt_add_test(observability_test nlohmann_json::nlohmann_json)
target_compile_definitions(observability_test PRIVATE PATHTRACER_EXE="$<TARGET_FILE:pathtracer>"
                                                      MPIEXEC_EXE="${MPIEXEC_EXECUTABLE}")
add_dependencies(observability_test pathtracer)

# Animation through the program, alone and under mpirun at 1-3 ranks: --frame K against --frames N for
# every strategy, the --output pattern, frames in flight, --checkpoint, --video (needs ffmpeg/ffprobe).
pt_add_test(animation_cli_test nlohmann_json::nlohmann_json)
target_compile_definitions(animation_cli_test PRIVATE ${PT_SCENE_DIRS} PATHTRACER_EXE="$<TARGET_FILE:pathtracer>"
                                                      MPIEXEC_EXE="${MPIEXEC_EXECUTABLE}")
add_dependencies(animation_cli_test pathtracer)

# Instrumented (WQ_SANITIZE), the program tests' own sources compile at -O0 instead of the -O1 of
# tests/CMakeLists.txt: they only start the program and compare what it printed and wrote, so their
# speed does not show, and under ASan+UBSan they are the slowest test sources to compile (-O1 36-40
# CPU-s, -O0 21 for observability_test.cpp and animation_cli_test.cpp, measured). The program they
# start is built as before.
if(WQ_SANITIZE)
  set_source_files_properties(cli_test.cpp scene_cli_test.cpp mpi_cli_test.cpp observability_test.cpp
                              animation_cli_test.cpp PROPERTIES COMPILE_OPTIONS -O0)
endif()

# A worker's memory is bounded by options, not by the image (spawns mpirun -np 2 per case).
if(NOT WQ_SANITIZE)
add_executable(worker_memory_test worker_memory_test.cpp)
target_link_libraries(worker_memory_test PRIVATE nlohmann_json::nlohmann_json GTest::gtest_main
                                                 $<BUILD_INTERFACE:wq_warnings>)
target_compile_definitions(worker_memory_test PRIVATE PATHTRACER_EXE="$<TARGET_FILE:pathtracer>"
                                                      MPIEXEC_EXE="${MPIEXEC_EXECUTABLE}")
add_dependencies(worker_memory_test pathtracer)
# Not under the sanitizers: it measures resident memory, which AddressSanitizer's shadow memory and
# quarantine inflate by design (and its 2048x1536 renders would take most of an hour instrumented).
# One label only: gtest_discover_tests writes a list's items as separate words, so "a;b" would
# become the label a and a property named b (which is how "pathtracer;mpi" once swallowed
# PROCESSORS and TIMEOUT here).
wq_discover_gtests(worker_memory_test TEST_PREFIX "pt."
                     PROPERTIES LABELS unsanitized_only PROCESSORS 2 TIMEOUT 900)
endif()

# A short, seeded run of the randomised MPI stress (bench/scripts/mpi_stress.py runs hundreds): random
# ranks, strategy, policy, prefetch, grain, threads, coordinator, threading level, size and delays.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME pt.mpi_stress_short
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/bench/scripts/mpi_stress.py --build ${CMAKE_BINARY_DIR}
                 --runs 16 --seed 20261215 --mpiexec ${MPIEXEC_EXECUTABLE} --timeout 100)
set_tests_properties(pt.mpi_stress_short PROPERTIES TIMEOUT 600 PROCESSORS 2 LABELS "pathtracer;mpi"
                                                    ENVIRONMENT "${WQ_MPI_TEST_ENVIRONMENT}")

# The same bits at every instruction-set level: the default build (PT_ARCH) against the same program
# built for lower levels (pathtracer_<level>, made by this build: PT_ARCH_VARIANTS).
add_test(NAME pt.same_bits_at_baseline_x86_64
         COMMAND ${PROJECT_SOURCE_DIR}/tests/arch/same_bits_at_baseline.sh ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE:pathtracer> ${PT_ARCH_RESOLVED} ${PT_ARCH_VARIANT_EXES})
# Not under the sanitizers: no variant is built there, and an instrumented binary among them would test
# nothing the plain pass does not.
set_tests_properties(pt.same_bits_at_baseline_x86_64 PROPERTIES TIMEOUT 600 PROCESSORS 2
                                                                LABELS "pathtracer;unsanitized_only"
                                                                SKIP_RETURN_CODE 77)

# A stopped rank (SIGSTOP) costs only its rows: continued, or never (the job ends by itself with
# status 3), for four strategies at 2 ranks, always the serial checksum (stalled_rank.sh).
add_test(NAME pt.stalled_rank.np2
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/stalled_rank.sh $<TARGET_FILE:pathtracer>
                 -- ${MPIEXEC_EXECUTABLE} ${MPIEXEC_PREFLAGS} ${WQ_MPIEXEC_FLAGS})
# One processor: the renders sleep most of the time (--random-delay), and rank 1 is stopped.
# unsanitized_only: half of its jobs end through MPI_Abort (exit status 3), whose status an
# instrumented rank 0's exit-time leak report could replace; not tried under the sanitizers.
set_tests_properties(pt.stalled_rank.np2 PROPERTIES TIMEOUT 600 PROCESSORS 1 COST 30
                     LABELS "pathtracer;mpi;np2;unsanitized_only" ENVIRONMENT "${WQ_MPI_TEST_ENVIRONMENT}")

# Resume after a killed render: every strategy killed twice with SIGKILL (mpirun, then one rank),
# resumed to the serial checksum, at 1, 2 and 3 ranks; damaged checkpoints (kill_and_resume.sh).
foreach(ranks 1 2 3)
  add_test(NAME pt.kill_and_resume.np${ranks}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/kill_and_resume.sh $<TARGET_FILE:pathtracer> ${ranks}
                   -- ${MPIEXEC_EXECUTABLE} ${MPIEXEC_PREFLAGS} ${WQ_MPIEXEC_FLAGS})
  # One processor, not min(ranks, 2) as for other MPI tests: the renders are tiny (48x36 at 4 spp)
  # and made to last by --random-delay, so the ranks sleep most of the time (10-12 s of CPU in
  # 40 s at 1 and 3 ranks, measured); a neighbour only makes the renders longer, which the kills do
  # not mind. COST: the longest program tests (30-35 s each), started first, not last in a fresh
  # clone (no CTestCostData yet), where they would be the tail of the run.
  set_tests_properties(pt.kill_and_resume.np${ranks} PROPERTIES TIMEOUT 600 PROCESSORS 1 COST 35
                       LABELS "pathtracer;mpi;np${ranks}" ENVIRONMENT "${WQ_MPI_TEST_ENVIRONMENT}")
endforeach()
