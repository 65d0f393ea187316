# Label "inprocess": the strategies run by threads in one process (no MPI). These are the suites
# scripts/test-sanitizers runs under ThreadSanitizer, whose reports inside an uninstrumented MPI
# library would be noise.

# Chunk-size policies of master-worker self-scheduling (wq/chunk/*.hpp): the published rules against
# hand-computed sequences, the policies' state, and the parsing of policy specifications.
add_executable(chunk_policy_test chunk_policy_test.cpp)
target_link_libraries(chunk_policy_test PRIVATE wq::wq GTest::gtest_main wq_warnings)
wq_discover_gtests(chunk_policy_test DISCOVERY_TIMEOUT 60)

add_executable(inprocess_strategy_test inprocess_strategy_test.cpp)
target_link_libraries(inprocess_strategy_test PRIVATE wq::wq GTest::gtest_main wq_warnings)
wq_discover_gtests(inprocess_strategy_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS inprocess)

# master_worker with groups (Options::group_size): every policy, 1-8 ranks, group sizes 1-4,
# delays, a slow group, every coordinator placement, retries, a resumed journal, bad options.
add_executable(group_master_test group_master_test.cpp)
target_link_libraries(group_master_test PRIVATE wq::wq GTest::gtest_main wq_warnings)
wq_discover_gtests(group_master_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS inprocess)

# The engine: coordinator modes, result pieces, one message per chunk, strategies and policies as objects.
add_executable(engine_test engine_test.cpp)
target_link_libraries(engine_test PRIVATE wq::wq GTest::gtest_main wq_warnings)
wq_discover_gtests(engine_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS inprocess)

# wq::reduce (the same bits for every schedule) and wq::map_local (results stay where computed).
add_executable(reduce_test reduce_test.cpp)
target_link_libraries(reduce_test PRIVATE wq::wq GTest::gtest_main wq_warnings)
wq_discover_gtests(reduce_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS inprocess)
add_executable(mpi_reduce_test mpi_reduce_test.cpp)
target_link_libraries(mpi_reduce_test PRIVATE wq::wq wq::mpi_gtest_main wq_warnings)
wq_add_mpi_test(NAME mpi_reduce TARGET mpi_reduce_test RANKS 1 2 3 4 TIMEOUT 120)

add_executable(mpi_strategy_test mpi_strategy_test.cpp)
target_link_libraries(mpi_strategy_test PRIVATE wq::wq wq::mpi_gtest_main wq_warnings)
wq_add_mpi_test(NAME mpi_strategy TARGET mpi_strategy_test RANKS 1 2 3 4 TIMEOUT 300)
# Below MPI_THREAD_MULTIPLE the coordinator runs inline; with single, found by plain probes too.
wq_add_mpi_test(NAME mpi_strategy_funneled TARGET mpi_strategy_test RANKS 1 2 3 4 TIMEOUT 300
                ARGS --mpi-threading=funneled)
wq_add_mpi_test(NAME mpi_strategy_single TARGET mpi_strategy_test RANKS 1 2 3 4 TIMEOUT 300
                ARGS --mpi-threading=single ENVIRONMENT WQ_MPI_PROBE=plain)

# Whether a libwq thread spins while it waits is measured by bench/libwq/waiting_bench.cpp (wq_waiting_bench):
# its threshold is a share of the wall time, which the machine's load moves.

# Strategy tests that reach into the strategies' internal headers; the tests play ranks through an
# observed in-process transport (tests/support/observed_transport.hpp).
# COST: their seeded many-run tests are the longest in-process tests (6-7 s each uninstrumented,
# 18-19 s under ASan, 12 s under TSan): started first in a fresh clone (no CTestCostData yet) rather
# than last, where one of them alone would be the tail of the run.
foreach(test adaptive_test work_stealing_test)
  add_executable(${test} ${test}.cpp)
  target_include_directories(${test} PRIVATE ${PROJECT_SOURCE_DIR}/libwq/src)
  target_link_libraries(${test} PRIVATE wq::wq wq::test_inprocess GTest::gtest_main wq_warnings)
  wq_discover_gtests(${test} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS inprocess COST 10)
endforeach()

# Observability: trace events, item costs and progress, for every strategy (in-process).
find_package(nlohmann_json 3 REQUIRED)
add_executable(trace_test trace_test.cpp)
target_include_directories(trace_test PRIVATE ${PROJECT_SOURCE_DIR}/libwq/src)  # the message tags
target_link_libraries(trace_test PRIVATE wq::wq wq::test_inprocess nlohmann_json::nlohmann_json GTest::gtest_main
                                         wq_warnings)
wq_discover_gtests(trace_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS inprocess)

# wq::expand (open-ended work: tasks that spawn tasks, the serial bits for every schedule).
add_executable(expand_test expand_test.cpp)
target_link_libraries(expand_test PRIVATE wq::wq GTest::gtest_main wq_warnings)
wq_discover_gtests(expand_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS inprocess)
add_executable(mpi_expand_test mpi_expand_test.cpp)
target_link_libraries(mpi_expand_test PRIVATE wq::wq wq::mpi_gtest_main wq_warnings)
wq_add_mpi_test(NAME mpi_expand TARGET mpi_expand_test RANKS 1 2 3 4 TIMEOUT 120)

# The resume journal: replayed results, only the missing items computed, damaged journals cut back.
add_executable(journal_test journal_test.cpp)
target_link_libraries(journal_test PRIVATE wq::wq GTest::gtest_main wq_warnings)
wq_discover_gtests(journal_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS inprocess)

# Retries of failing items: computed again on another rank, the run succeeds or ends naming the item.
add_executable(retry_test retry_test.cpp)
target_link_libraries(retry_test PRIVATE wq::wq GTest::gtest_main wq_warnings)
wq_discover_gtests(retry_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS inprocess)

# Re-issue of outstanding work and runs that end without a stopped rank (Options::reissue,
# Options::silent_rank_s): every strategy, the stop forced by a flag in the body.
add_executable(reissue_test reissue_test.cpp)
target_link_libraries(reissue_test PRIVATE wq::wq GTest::gtest_main wq_warnings)
wq_discover_gtests(reissue_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS inprocess)

# The soak (soak.cpp): seeded in-process runs of random strategies, policies, placements, sizes and
# delays, each item exactly once in its slot, no hang. ctest runs WQ_SOAK_RUNS of them (400; the
# sanitizer passes 100, instrumented runs being 5-10 times slower); `wq_soak --runs 10000` is the
# full soak.
set(WQ_SOAK_RUNS 400 CACHE STRING "How many seeded runs the test wq.soak makes")
add_executable(wq_soak soak.cpp)
target_link_libraries(wq_soak PRIVATE wq::wq wq_warnings)
add_test(NAME wq.soak COMMAND wq_soak --runs ${WQ_SOAK_RUNS} --seed 20261217 --watchdog 120)
set_tests_properties(wq.soak PROPERTIES TIMEOUT 600 PROCESSORS 2 LABELS inprocess)
wq_label_targets(inprocess wq_soak)

# Hostile messages: every wire decoder refuses truncated, oversized and malformed payloads.
add_executable(reissue_book_test reissue_book_test.cpp)
target_include_directories(reissue_book_test PRIVATE ${PROJECT_SOURCE_DIR}/libwq/src)
target_link_libraries(reissue_book_test PRIVATE wq::wq GTest::gtest_main wq_warnings)
wq_discover_gtests(reissue_book_test DISCOVERY_TIMEOUT 60)

add_executable(messages_test messages_test.cpp)
target_include_directories(messages_test PRIVATE ${PROJECT_SOURCE_DIR}/libwq/src)
target_link_libraries(messages_test PRIVATE wq::wq GTest::gtest_main wq_warnings)
wq_discover_gtests(messages_test DISCOVERY_TIMEOUT 60)

# Strategy auto without a simulator: speeds from a cost map, the default and why, a chooser's answer.
add_executable(auto_strategy_test auto_strategy_test.cpp)
target_link_libraries(auto_strategy_test PRIVATE wq::wq GTest::gtest_main wq_warnings)
wq_discover_gtests(auto_strategy_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 LABELS inprocess)

# libwq over SimGrid (wq::sim), only where SimGrid is found (WQ_WITH_SIMGRID). Label simgrid.
# Instrumented (WQ_SANITIZE), SimGrid runs each actor on a thread of its own (contexts/factory:thread):
# its default contexts switch stacks behind AddressSanitizer's back (reports of stack-use-after-return
# and stack-buffer-overflow in our frames on actors' stacks, tried here), and Debian's SimGrid is not
# built with the fiber annotations that would tell it. The simulated results are the same.
set(_wq_sim_cfg "")
if(WQ_SANITIZE)
  set(_wq_sim_cfg --cfg contexts/factory:thread)
endif()
if(WQ_SIMGRID_ENABLED)
  add_executable(sim_transport_test sim_transport_test.cpp)
  target_link_libraries(sim_transport_test PRIVATE wq::sim GTest::gtest_main wq_warnings)
  target_include_directories(sim_transport_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  string(REPLACE ";" " " _wq_sim_test_cfg "${_wq_sim_cfg}")
  string(REPLACE "--cfg " "" _wq_sim_test_cfg "${_wq_sim_test_cfg}")
  wq_discover_gtests(sim_transport_test DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 120 LABELS simgrid ENVIRONMENT "WQ_SIM_TEST_CFG=${_wq_sim_test_cfg}")
  # The fifo network (wq::sim::Network::fifo) against SimGrid's sharing.
  add_executable(sim_fifo_network_test sim_fifo_network_test.cpp)
  target_link_libraries(sim_fifo_network_test PRIVATE wq::sim GTest::gtest_main wq_warnings)
  target_include_directories(sim_fifo_network_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  wq_discover_gtests(sim_fifo_network_test DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 120 LABELS simgrid ENVIRONMENT "WQ_SIM_TEST_CFG=${_wq_sim_test_cfg}")
  # Strategy auto's simulator: the candidates, the shortest prediction chosen, the time budget.
  add_executable(sim_choose_test sim_choose_test.cpp)
  target_link_libraries(sim_choose_test PRIVATE wq::sim GTest::gtest_main wq_warnings)
  target_include_directories(sim_choose_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  wq_discover_gtests(sim_choose_test DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 120 LABELS simgrid ENVIRONMENT "WQ_SIM_TEST_CFG=${_wq_sim_test_cfg}")
endif()

# wq_simulate's command line: bad input is one sentence and exit status 2; two runs print the same
# bytes; a cost file (the path tracer's --costs format) is read.
if(WQ_SIMGRID_ENABLED)
  set(_wq_sim $<TARGET_FILE:wq_simulate>)
  string(REPLACE ";" " " _wq_sim_flags "${_wq_sim_cfg}")
  set(_wq_bad_inputs
    "ranks_zero|--ranks 0"
    "group_size_negative|--group-size -1"
    "group_size_without_master_worker|--strategy static_block --group-size 2"
    "unknown_strategy|--strategy bogus"
    "bad_chunk|--chunk fixed:0"
    "bad_cost_model|--cost-model gamma:1"
    "negative_mean|--cost-model uniform:-1"
    "missing_costs_file|--costs /nonexistent/costs.csv"
    "costs_and_model|--costs a.csv --cost-model uniform:1"
    "items_with_costs|--costs a.csv --items 4"
    "spread_too_large|--speed-spread 1"
    "missing_platform|--platform /nonexistent/platform.xml"
    "unknown_option|--frobnicate"
    "dedicated_alone|--ranks 1 --coordinator dedicated"
    "auto_with_platform|--strategy auto --platform ${CMAKE_CURRENT_SOURCE_DIR}/sim_two_hosts.xml"
    "stall_not_three_fields|--stall 1:0.5"
    "stall_rank_out_of_range|--ranks 4 --stall 4:0:1"
    "stall_not_a_number|--stall 1:soon:1"
    "stall_zero_duration|--stall 1:0:0"
    "stall_dead_rank_0|--stall 0:1:inf"
    "stalls_overlap|--stall 1:0:2 --stall 1:1:2"
    "slow_below_1|--slow 1:0.5"
    "slow_twice|--slow 1:2 --slow 1:3"
    "reissue_bad|--reissue maybe"
    "network_bad|--network ideal"
    "network_with_platform|--network fifo --platform ${CMAKE_CURRENT_SOURCE_DIR}/sim_two_hosts.xml"
    "silent_rank_s_zero|--silent-rank-s 0")
  foreach(case IN LISTS _wq_bad_inputs)
    string(REPLACE "|" ";" parts "${case}")
    list(GET parts 0 name)
    list(GET parts 1 arguments)
    add_test(NAME wq_simulate.bad_input.${name}
             COMMAND sh -c "\"$0\" ${arguments} ${_wq_sim_flags} 2>err-${name}.txt; status=$?; cat err-${name}.txt; test $status -eq 2 && test $(wc -l < err-${name}.txt) -eq 1"
                     ${_wq_sim})
    set_tests_properties(wq_simulate.bad_input.${name} PROPERTIES LABELS simgrid TIMEOUT 30)
  endforeach()
  add_test(NAME wq_simulate.deterministic
           COMMAND sh -c "a=$(\"$0\" --ranks 16 --items 2000 --strategy work_stealing --cost-model exponential:0.001 --speed-spread 0.3 --json ${_wq_sim_flags}) && b=$(\"$0\" --ranks 16 --items 2000 --strategy work_stealing --cost-model exponential:0.001 --speed-spread 0.3 --json ${_wq_sim_flags}) && echo \"$a\" && test -n \"$a\" && test \"$a\" = \"$b\""
                   ${_wq_sim})
  add_test(NAME wq_simulate.reads_a_cost_file
           COMMAND sh -c "printf 'item,rank,seconds\\n0,0,0.001\\n2,1,0.003\\n1,1,0.002\\n' > costs.csv && out=$(\"$0\" --costs costs.csv --ranks 2 --result-bytes 100 --json ${_wq_sim_flags}) && echo \"$out\" && echo \"$out\" | grep -q '\"items\":3' && echo \"$out\" | grep -q '\"work_s\":0.006' && echo \"$out\" | grep -q '\"makespan_s\"' && echo \"$out\" | grep -q '\"efficiency\"'"
                   ${_wq_sim})
  add_test(NAME wq_simulate.platform_file
           COMMAND sh -c "out=$(\"$0\" --platform \"$1\" --ranks 3 --items 300 --strategy static_block --json ${_wq_sim_flags}) && echo \"$out\" && echo \"$out\" | grep -q '\"ranks\":3' && echo \"$out\" | grep -q '\"items\":300'"
                   ${_wq_sim} ${CMAKE_CURRENT_SOURCE_DIR}/sim_two_hosts.xml)
  # A dead rank: left behind, named in the JSON, its items re-issued; without re-issue the run cannot
  # end, and the time limit stops it (exit 1) with the dead rank named.
  add_test(NAME wq_simulate.dead_rank_left_behind
           COMMAND sh -c "out=$(\"$0\" --ranks 8 --items 400 --stall 3:0.02:inf --silent-rank-s 0.05 --json ${_wq_sim_flags}) && echo \"$out\" && echo \"$out\" | grep -q '\"left_behind\":\\[3\\]' && echo \"$out\" | grep -q '\"dead\":\\[3\\]' && ! echo \"$out\" | grep -q '\"reissued_items\":0,'"
                   ${_wq_sim})
  add_test(NAME wq_simulate.dead_rank_without_reissue_stops_at_the_time_limit
           COMMAND sh -c "\"$0\" --ranks 4 --items 200 --stall 1:0.01:inf --reissue off --time-limit 1 ${_wq_sim_flags} 2>err.txt; status=$?; cat err.txt; test $status -eq 1 && grep -q '1 (dead)' err.txt"
                   ${_wq_sim})
  # --strategy auto: the default's run, the choice on estimated speeds, the choice's run, in the JSON.
  add_test(NAME wq_simulate.strategy_auto
           COMMAND sh -c "out=$(\"$0\" --ranks 8 --items 2000 --strategy auto --cost-model exponential:0.001 --speed-spread 0.5 --json ${_wq_sim_flags}) && echo \"$out\" && echo \"$out\" | grep -q '\"auto\":{' && echo \"$out\" | grep -q '\"predicted_gain\"' && echo \"$out\" | grep -q '\"default_makespan_s\"' && echo \"$out\" | grep -q '\"candidates\":\\[{'"
                   ${_wq_sim})
  set_tests_properties(wq_simulate.deterministic wq_simulate.reads_a_cost_file wq_simulate.platform_file
                       wq_simulate.strategy_auto PROPERTIES LABELS simgrid TIMEOUT 60)
  # A dead rank's actor never ends on a thread of its own (the sanitizer builds' SimGrid contexts):
  # see actors_on_threads() in sim_transport_test.cpp. The plain build runs these.
  set_tests_properties(wq_simulate.dead_rank_left_behind wq_simulate.dead_rank_without_reissue_stops_at_the_time_limit
                       PROPERTIES LABELS "simgrid;unsanitized_only" TIMEOUT 60)
  wq_label_targets(simgrid wq_simulate)
endif()

# wq::Loop, the pull-style loop (in-process): every strategy and policy at 1-4 ranks, failed ranges,
# groups, a resumed journal, misuse, a loop left in the middle.
add_executable(loop_test loop_test.cpp)
target_link_libraries(loop_test PRIVATE wq::wq GTest::gtest_main wq_warnings)
wq_discover_gtests(loop_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS inprocess)
