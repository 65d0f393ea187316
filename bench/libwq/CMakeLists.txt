find_package(Boost 1.74 REQUIRED COMPONENTS mpi)
add_executable(wq_overhead_bench overhead_bench.cpp)
target_link_libraries(wq_overhead_bench PRIVATE wq::wq benchmark::benchmark wq_warnings)

# No libwq thread spins while it waits: the coordinator thread's CPU share, against its threshold
# (waiting_bench.cpp says how to run it).
add_executable(wq_waiting_bench waiting_bench.cpp)
target_link_libraries(wq_waiting_bench PRIVATE wq::wq Boost::mpi wq_warnings)
