find_package(Boost 1.74 REQUIRED COMPONENTS mpi)
add_executable(wq_overhead_bench overhead_bench.cpp)
target_link_libraries(wq_overhead_bench PRIVATE wq::wq benchmark::benchmark wq_warnings)

# No libwq thread spins while it waits: the coordinator thread's CPU share, against its threshold
# (waiting_bench.cpp says how to run it).
add_executable(wq_waiting_bench waiting_bench.cpp)
target_link_libraries(wq_waiting_bench PRIVATE wq::wq Boost::mpi wq_warnings)

# wq::Loop and the C API against wq::map: overhead per chunk, and a skewed spin workload (issue 25).
add_executable(wq_loop_bench loop_bench.cpp)
target_link_libraries(wq_loop_bench PRIVATE wq::wq wq::c benchmark::benchmark wq_warnings)
