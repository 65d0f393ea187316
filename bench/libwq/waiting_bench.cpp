// No libwq thread burns a core while it waits: the coordinator thread's CPU time under rendezvous
// traffic, against a threshold. A benchmark, not a test: the share is of the run's wall time, which
// the machine's load moves (it was a test, mpi_waiting.np2, until issue 27).
//
//   mpirun -np 2 --bind-to none build/bench/libwq/wq_waiting_bench [--max-percent 5] [--items 60]
//                                                                   [--item-ms 20]
//
// At 2 ranks the workers busy-compute about --item-ms per item and return 64 KB per item: far above
// Open MPI's 4 KB eager limit, so every result travels by rendezvous and completes only when its
// sender, busy with its next item, enters MPI again. A coordinator thread that waited inside MPI (a
// blocking MPI_Mrecv or MPI_Wait) would spin through that whole time. Its own CPU time (getrusage
// RUSAGE_THREAD on that thread, RunReport's coordinator_thread_cpu_s) must stay below --max-percent
// of the run's wall time, for a strategy with scheduling messages (master_worker) and for one that
// sends nothing but results (static_cyclic). Rank 0 prints one line per strategy; the exit status
// is 1 on every rank if a strategy is over the threshold, 2 for bad arguments. Run it on a quiet
// machine: beside two CPU hogs the share rose from about 1-1.5 % to 2.4-2.7 %; a thread that spun
// would get a fair share of a core, over 25 % of the wall time, however loaded the machine.

#include <chrono>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <boost/mpi/collectives.hpp>
#include <boost/mpi/communicator.hpp>
#include <boost/mpi/environment.hpp>
#include <malloc.h>

#include <wq/wq.hpp>

namespace {

/// The command line; a bad value is one sentence and exit status 2.
struct Arguments {
    double max_percent = 5.0;
    std::size_t items = 60;
    double item_s = 0.02;
    bool help = false;  ///< --help: print the usage and do nothing else
};

/// A positive number from `text`, or nothing.
std::optional<double> positive(std::string_view text) {
    try {
        std::size_t used = 0;
        const double value = std::stod(std::string(text), &used);
        if (used == text.size() && value > 0.0)
            return value;
    } catch (const std::exception&) {
    }
    return std::nullopt;
}

/// Parses argv; prints the error (rank 0) and returns nothing for bad input.
std::optional<Arguments> parse(int argc, char** argv, bool print) {
    Arguments args;
    auto complain = [&](const std::string& message) -> std::optional<Arguments> {
        if (print)
            std::fprintf(stderr, "wq_waiting_bench: %s\n", message.c_str());
        return std::nullopt;
    };
    for (int i = 1; i < argc; ++i) {
        const std::string_view flag = argv[i];
        if (flag == "--help" || flag == "-h") {
            if (print)
                std::printf(
                    "usage: wq_waiting_bench [--max-percent P] [--items N] [--item-ms MS]\n"
                    "(under mpirun -np 2; see bench/libwq/waiting_bench.cpp)\n");
            args.help = true;
            return args;
        }
        if (i + 1 >= argc)
            return complain("'" + std::string(flag) + "' needs a value (see --help)");
        const auto value = positive(argv[++i]);
        if (!value)
            return complain(std::string(flag) + " takes a positive number, not '" + argv[i] + "'");
        if (flag == "--max-percent") {
            args.max_percent = *value;
        } else if (flag == "--items") {
            if (*value != static_cast<double>(static_cast<std::size_t>(*value)))
                return complain("--items takes a whole number, not '" + std::string(argv[i]) + "'");
            args.items = static_cast<std::size_t>(*value);
        } else if (flag == "--item-ms") {
            args.item_s = *value / 1000.0;
        } else {
            return complain("unknown option '" + std::string(flag) + "' (see --help)");
        }
    }
    return args;
}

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

/// Runs both strategies; returns how many were over the threshold (on rank 0; 0 elsewhere).
int measure(const Arguments& args) {
    const boost::mpi::communicator world;
    wq::MpiTransport transport(world);
    if (!transport.supports_threads()) {
        if (world.rank() == 0)
            std::fprintf(stderr,
                         "wq_waiting_bench: MPI gives no MPI_THREAD_MULTIPLE: no coordinator thread\n");
        return 1;
    }
    int over = 0;
    for (const char* strategy : {"master_worker", "static_cyclic"}) {
        wq::Options options;
        options.strategy = strategy;
        options.chunk = "ss";
        std::size_t received = 0;
        const wq::RunReport report = wq::map_to(
            transport, args.items, [&](std::size_t item) { return busy_item(item, args.item_s); },
            [&](std::size_t, std::vector<double>&& result) { received += result.size() == 8192 ? 1 : 0; },
            options);
        if (world.rank() != 0)
            continue;
        // The thread's own CPU time is exact; the turns rank 0's worker takes between its items are
        // work, not waiting, and timed by the wall clock, which a loaded machine inflates.
        const double percent = 100.0 * report.coordinator_thread_cpu_s / report.wall_s;
        const bool ok = received == args.items && report.coordinator == wq::CoordinatorMode::thread &&
                        report.coordinator_thread_cpu_s > 0.0 && percent < args.max_percent;
        std::printf(
            "%s: coordinator thread %.4f s of CPU in %.3f s, %.2f %% (threshold %.2f %%; with rank 0's "
            "worker's turns %.4f s)%s\n",
            strategy, report.coordinator_thread_cpu_s, report.wall_s, percent, args.max_percent,
            report.coordinator_cpu_s, ok ? "" : ": OVER");
        over += ok ? 0 : 1;
    }
    return over;
}

}  // namespace

int main(int argc, char** argv) {
    try {
        const boost::mpi::environment env(argc, argv, boost::mpi::threading::multiple);
        const boost::mpi::communicator world;
        const auto args = parse(argc, argv, world.rank() == 0);
        if (!args)
            return 2;
        if (args->help)
            return EXIT_SUCCESS;
        // glibc hands freed memory above 128 KB at the top of a heap back to the kernel and faults it
        // in again at the next allocation, with TLB shootdowns across the process's threads (costly in
        // these virtual machines): the sink's freeing of each 64 KB result would be charged to the
        // coordinator thread. That is the allocator's policy, not waiting, so it is turned off here.
        mallopt(M_TRIM_THRESHOLD, 256 << 20);
        int over = measure(*args);
        boost::mpi::broadcast(world, over, 0);
        return over == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
    } catch (const std::exception& error) {
        std::fprintf(stderr, "wq_waiting_bench: %s\n", error.what());
        return EXIT_FAILURE;
    }
}
