// No libwq thread burns a core while it waits. At 2 ranks the workers busy-compute about 20 ms per
// item and return 64 KB per item: far above Open MPI's 4 KB eager limit, so every result travels by
// rendezvous and completes only when its sender, busy with its next item, enters MPI again. A
// coordinator thread that waited inside MPI (a blocking MPI_Mrecv or MPI_Wait) would spin through
// that whole time. Its own CPU time (getrusage RUSAGE_THREAD on that thread, RunReport's
// coordinator_thread_cpu_s) must stay below 5 % of the run's wall time, for a strategy with
// scheduling messages and for one that sends nothing but results. Measured beside two CPU hogs
// (CI's second pass) it rose from about 1-1.5 % to 2.4-2.7 %; a thread that spun would get a fair
// share of a core, over 25 % of the wall time, however loaded the machine.

#include <chrono>
#include <cstddef>
#include <cstdio>
#include <string>
#include <vector>

#include <boost/mpi/communicator.hpp>
#include <gtest/gtest.h>
#include <malloc.h>
#include <wq_test_support.hpp>

#include <wq/wq.hpp>

namespace {

// About `seconds` of work on this core (not a sleep: the point is a sender that is busy).
std::vector<double> busy_item(std::size_t item, double seconds) {
    const auto start = std::chrono::steady_clock::now();
    double x = static_cast<double>(item);
    while (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() < seconds) {
        for (int k = 0; k < 1000; ++k)
            x = x * 0.999999 + 1e-9;
    }
    return std::vector<double>(8192, x);  // 64 KB
}

TEST(MpiWaiting, the_coordinator_thread_uses_under_5_percent_of_the_wall_time) {
    // glibc hands freed memory above 128 KB at the top of a heap back to the kernel and faults it in
    // again at the next allocation, with TLB shootdowns across the process's threads (costly in
    // these virtual machines): the sink's freeing of each 64 KB result would be charged to the
    // coordinator thread. That is the allocator's policy, not waiting, so it is turned off here.
    mallopt(M_TRIM_THRESHOLD, 256 << 20);
    const boost::mpi::communicator world;
    wq::MpiTransport transport(world);
    if (!transport.supports_threads())
        GTEST_SKIP() << "no MPI_THREAD_MULTIPLE: the coordinator runs inline, on no thread of its own";
    for (const char* strategy : {"master_worker", "static_cyclic"}) {
        wq::Options options;
        options.strategy = strategy;
        options.chunk = "ss";
        std::size_t received = 0;
        const wq::RunReport report = wq::map_to(
            transport, 60, [](std::size_t item) { return busy_item(item, 0.02); },
            [&](std::size_t, std::vector<double>&& result) { received += result.size() == 8192 ? 1 : 0; },
            options);
        if (world.rank() != 0)
            continue;
        EXPECT_EQ(received, 60U);
        EXPECT_EQ(report.coordinator, wq::CoordinatorMode::thread);
        // The thread's own CPU time is exact; the turns rank 0's worker takes between its items are
        // work, not waiting, and timed by the wall clock, which a loaded machine inflates.
        std::printf(
            "%s: coordinator thread %.4f s of CPU in %.3f s, %.2f %% (with rank 0's worker's turns "
            "%.4f s)\n",
            strategy, report.coordinator_thread_cpu_s, report.wall_s,
            100.0 * report.coordinator_thread_cpu_s / report.wall_s, report.coordinator_cpu_s);
        EXPECT_GT(report.coordinator_thread_cpu_s, 0.0) << strategy << ": the measurement itself must work";
        EXPECT_LT(report.coordinator_thread_cpu_s, 0.05 * report.wall_s)
            << strategy << ": the coordinator thread used " << report.coordinator_thread_cpu_s
            << " s of CPU in a " << report.wall_s << " s run";
    }
}

}  // namespace
