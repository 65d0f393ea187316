# The tests of label `cluster`: MPI jobs across the nodes of the emulated cluster that
# scripts/test-cluster makes (network namespaces with hostnames of their own, TCP between them). Each
# checks where its ranks ran, so it fails if the job ran on one host; outside scripts/test-cluster
# each one is skipped (exit status 77). They share the cluster's nodes (one kills every process of a
# node, one caps a node's link), so they run one at a time (RESOURCE_LOCK).
set(cluster_dir ${CMAKE_CURRENT_SOURCE_DIR})

add_executable(cluster_retry_test cluster_retry_test.cpp)
target_include_directories(cluster_retry_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/libwq)
target_link_libraries(cluster_retry_test PRIVATE wq::wq wq::mpi_gtest_main wq_warnings)

# add_cluster_test(NAME <name> TIMEOUT <s> COMMAND <command>...)
function(add_cluster_test)
  cmake_parse_arguments(PARSE_ARGV 0 arg "" "NAME;TIMEOUT" "COMMAND")
  add_test(NAME cluster.${arg_NAME} COMMAND ${arg_COMMAND})
  set_tests_properties(
    cluster.${arg_NAME}
    PROPERTIES LABELS cluster
               SKIP_RETURN_CODE 77
               RESOURCE_LOCK wq_cluster
               PROCESSORS 2
               TIMEOUT ${arg_TIMEOUT}
               ENVIRONMENT "OMP_NUM_THREADS=1;GTEST_COLOR=no;PYTHONDONTWRITEBYTECODE=1;${WQ_MPI_TEST_ENVIRONMENT}")
endfunction()

if(WQ_BUILD_PATHTRACER)
  # Every strategy at 2-3 nodes x 1-2 ranks; 2 threads a rank at one layout.
  foreach(layout 2x1 2x2 3x1 3x2)
    add_cluster_test(NAME pathtracer.${layout} TIMEOUT 180
                     COMMAND bash ${cluster_dir}/pathtracer_strategies.sh $<TARGET_FILE:pathtracer> ${layout})
  endforeach()
  add_cluster_test(NAME pathtracer.2x1.threads2 TIMEOUT 180
                   COMMAND bash ${cluster_dir}/pathtracer_strategies.sh $<TARGET_FILE:pathtracer> 2x1 2)
  add_cluster_test(NAME resume_after_node_loss TIMEOUT 180
                   COMMAND bash ${cluster_dir}/resume_after_node_loss.sh $<TARGET_FILE:pathtracer>)
  add_cluster_test(NAME capped_node TIMEOUT 180
                   COMMAND bash ${cluster_dir}/capped_node.sh $<TARGET_FILE:pathtracer>)
endif()

# The examples' own --check: the distributed answer against a serial one on rank 0 (when the
# examples are built: the sanitizer builds leave them out of some passes).
if(TARGET wq_mandelbrot AND TARGET wq_sweep)
  add_cluster_test(NAME example_mandelbrot.3x1 TIMEOUT 120
                   COMMAND bash ${cluster_dir}/run_on_cluster.sh 3x1 $<TARGET_FILE:wq_mandelbrot>
                           --width 301 --height 199 --strategy master_worker --chunk gss --check)
  add_cluster_test(NAME example_sweep.2x2 TIMEOUT 120
                   COMMAND bash ${cluster_dir}/run_on_cluster.sh 2x2 $<TARGET_FILE:wq_sweep> --points 2000 --check)
  add_cluster_test(NAME example_sweep_dedicated.1,2 TIMEOUT 120
                   COMMAND bash ${cluster_dir}/run_on_cluster.sh 1,2 $<TARGET_FILE:wq_sweep> --points 2000
                           --coordinator dedicated --strategy work_stealing --check)
endif()

# Retries of items that fail on the other nodes, every strategy.
add_cluster_test(NAME retries.3x1 TIMEOUT 120
                 COMMAND bash ${cluster_dir}/run_on_cluster.sh 3x1 $<TARGET_FILE:cluster_retry_test>)
add_cluster_test(NAME retries.1,2 TIMEOUT 120
                 COMMAND bash ${cluster_dir}/run_on_cluster.sh 1,2 $<TARGET_FILE:cluster_retry_test>)

# The Python module's tests (tests/python/test_wq.py) on two nodes.
if(WQ_BUILD_PYTHON AND TARGET wq_python)
  add_cluster_test(NAME python.2x1 TIMEOUT 300
                   COMMAND bash ${cluster_dir}/run_on_cluster.sh 2x1 env PYTHONPATH=$<TARGET_FILE_DIR:wq_python>
                           ${Python_EXECUTABLE} -m pytest -q --color=no -p no:cacheprovider ${PROJECT_SOURCE_DIR}/tests/python)
endif()
