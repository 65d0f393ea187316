/// @file
/// main() for GoogleTest programs run under mpirun: link `wq_mpi_gtest_main` instead of
/// GTest::gtest_main. `--mpi-threading=LEVEL` (multiple, serialized, funneled, single; default
/// multiple) chooses the MPI threading level to start with.
///
/// A run in which no test runs fails (GoogleTest's own main returns 0 then).
///
/// Every rank runs the same tests. After each test the ranks agree on its outcome: a test failed if
/// it failed on any rank, and then every rank records it as failed, so that every rank exits
/// non-zero. Rank 0 alone prints (GoogleTest's usual output) and shows each failure that happened on
/// another rank, with that rank's number, file, line and message, as a failure of the test.

#include <array>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <functional>
#include <optional>
#include <random>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <boost/mpi/collectives.hpp>
#include <boost/mpi/communicator.hpp>
#include <boost/mpi/environment.hpp>
#include <boost/serialization/string.hpp>
#include <boost/serialization/vector.hpp>
#include <gtest/gtest.h>

namespace {

/// One failed assertion of one test on one rank.
struct Failure {
    std::string file;
    int line = -1;
    std::string message;

    template <class Archive>
    void serialize(Archive& archive, unsigned int /*version*/) {
        // clang-format off
        archive & file & line & message;
        // clang-format on
    }
};

/// Makes the outcome of each test the same on all ranks and reports other ranks' failures on rank 0.
///
/// Appended after the default printer: GoogleTest calls OnTestEnd listeners in reverse order, so
/// this one runs first and the failures it adds on rank 0 reach the printer before it prints the
/// test's verdict.
class MpiResultListener : public testing::EmptyTestEventListener {
public:
    explicit MpiResultListener(boost::mpi::communicator comm) : _comm(std::move(comm)) {}

    void OnTestEnd(const testing::TestInfo& test_info) override {
        const testing::TestResult& result = *test_info.result();
        const bool failed_here = result.Failed();
        const bool skipped_here = result.Skipped();

        // Step 1: how many ranks failed and skipped this test.
        const std::array<int, 2> counts_here = {failed_here ? 1 : 0, skipped_here ? 1 : 0};
        std::array<int, 2> counts = {0, 0};
        boost::mpi::all_reduce(_comm, counts_here.data(), static_cast<int>(counts.size()), counts.data(),
                               std::plus<>());
        const int failed_ranks = counts[0];
        const int skipped_ranks = counts[1];

        const std::string name = std::string(test_info.test_suite_name()) + "." + test_info.name();
        if (failed_ranks == 0) {
            if (_comm.rank() == 0 && skipped_ranks > 0 && skipped_ranks < _comm.size()) {
                std::printf("[ WARNING  ] %s skipped on %d of %d ranks only\n", name.c_str(), skipped_ranks,
                            _comm.size());
                std::fflush(stdout);
            }
            return;
        }

        // Step 2: collect the failed parts of every rank on rank 0.
        std::vector<Failure> failures_here;
        for (int i = 0; i < result.total_part_count(); ++i) {
            const testing::TestPartResult& part = result.GetTestPartResult(i);
            if (part.failed()) {
                failures_here.push_back({part.file_name() != nullptr ? part.file_name() : "",
                                         part.line_number(), part.message()});
            }
        }
        if (_comm.rank() == 0) {
            std::vector<std::vector<Failure>> failures_by_rank;
            boost::mpi::gather(_comm, failures_here, failures_by_rank, 0);
            report_on_root(name, failures_by_rank);
        } else {
            boost::mpi::gather(_comm, failures_here, 0);
            // Step 3: a test that failed elsewhere fails here too, so that this rank exits non-zero.
            if (!failed_here) {
                ADD_FAILURE() << name << " failed on " << failed_ranks << " other rank(s)";
            }
        }
    }

private:
    /// Adds the failures of ranks other than 0 to the test's result on rank 0, where the default
    /// printer shows them, and prints which ranks failed.
    void report_on_root(const std::string& name, const std::vector<std::vector<Failure>>& failures_by_rank) {
        std::string failed_on;
        for (int rank = 0; rank < static_cast<int>(failures_by_rank.size()); ++rank) {
            const auto& failures = failures_by_rank[static_cast<std::size_t>(rank)];
            if (failures.empty()) {
                continue;
            }
            failed_on += (failed_on.empty() ? "" : ", ") + std::to_string(rank);
            if (rank == 0) {
                continue;  // rank 0's own failures were printed as they happened
            }
            for (const Failure& failure : failures) {
                const std::string text = "on rank " + std::to_string(rank) + " of " +
                                         std::to_string(_comm.size()) + ":\n" + failure.message;
                GTEST_MESSAGE_AT_(failure.file.empty() ? nullptr : failure.file.c_str(), failure.line,
                                  text.c_str(), testing::TestPartResult::kNonFatalFailure);
            }
        }
        std::printf("[   MPI    ] %s failed on rank(s) %s of %d\n", name.c_str(), failed_on.c_str(),
                    _comm.size());
        std::fflush(stdout);
    }

    boost::mpi::communicator _comm;
};

/// With --gtest_shuffle and no seed each rank would pick its own order and the ranks would meet in
/// different tests' collectives: give all of them rank 0's seed.
void share_shuffle_seed(const boost::mpi::communicator& comm) {
    if (!GTEST_FLAG_GET(shuffle)) {
        return;
    }
    int seed = GTEST_FLAG_GET(random_seed);
    if (seed == 0 && comm.rank() == 0) {
        seed = static_cast<int>(std::random_device{}() % 99999U) + 1;  // GoogleTest's range: 1..99999
    }
    boost::mpi::broadcast(comm, seed, 0);
    GTEST_FLAG_SET(random_seed, seed);
}

/// Runs every test on every rank; returns EXIT_SUCCESS when no test failed on any rank.
int run_all_tests(int& argc, char** argv) {
    // The listener talks on its own communicator: nothing a test leaves behind can match its messages.
    const boost::mpi::communicator world;
    const boost::mpi::communicator comm(world, boost::mpi::comm_duplicate);

    testing::InitGoogleTest(&argc, argv);
    share_shuffle_seed(comm);

    testing::TestEventListeners& listeners = testing::UnitTest::GetInstance()->listeners();
    if (comm.rank() != 0) {
        delete listeners.Release(listeners.default_result_printer());
        delete listeners.Release(listeners.default_xml_generator());
    }
    auto* mpi_listener = new MpiResultListener(comm);
    listeners.Append(mpi_listener);  // owned by GoogleTest until released below

    int failed_here = RUN_ALL_TESTS() != 0 ? 1 : 0;
    // A run of no test at all is a suite that lost its cases (a filter that matches nothing, every
    // case disabled), not a pass. Listing the tests (--gtest_list_tests) runs none by design.
    if (!GTEST_FLAG_GET(list_tests) && testing::UnitTest::GetInstance()->test_to_run_count() == 0) {
        if (comm.rank() == 0) {
            std::fprintf(stderr,
                         "wq_mpi_gtest_main: no test ran (filter '%s'): a program that runs no case fails\n",
                         GTEST_FLAG_GET(filter).c_str());
        }
        failed_here = 1;
    }

    // Failures outside tests (a suite's SetUpTestSuite, an environment) are not seen by the listener.
    int failed_anywhere = 0;
    boost::mpi::all_reduce(comm, failed_here, failed_anywhere, boost::mpi::maximum<int>());

    // Free the listener's communicator before the environment finalizes MPI.
    delete listeners.Release(mpi_listener);
    return failed_anywhere != 0 ? EXIT_FAILURE : EXIT_SUCCESS;
}

}  // namespace

/// The threading level of `--mpi-threading=LEVEL` (removed from argv), multiple by default.
static std::optional<boost::mpi::threading::level> take_threading_flag(int& argc, char** argv) {
    constexpr std::string_view flag = "--mpi-threading=";
    std::optional<boost::mpi::threading::level> level = boost::mpi::threading::multiple;
    int kept = 1;
    for (int i = 1; i < argc; ++i) {
        const std::string_view arg = argv[i];
        if (!arg.starts_with(flag)) {
            argv[kept++] = argv[i];
            continue;
        }
        const std::string_view name = arg.substr(flag.size());
        level = name == "multiple"     ? std::optional(boost::mpi::threading::multiple)
                : name == "serialized" ? std::optional(boost::mpi::threading::serialized)
                : name == "funneled"   ? std::optional(boost::mpi::threading::funneled)
                : name == "single"     ? std::optional(boost::mpi::threading::single)
                                       : std::nullopt;
        if (!level)
            return std::nullopt;
    }
    argc = kept;
    argv[argc] = nullptr;
    return level;
}

int main(int argc, char** argv) {
    try {
        const auto level = take_threading_flag(argc, argv);
        if (!level) {
            std::fprintf(
                stderr,
                "wq_mpi_gtest_main: --mpi-threading takes multiple, serialized, funneled or single\n");
            return EXIT_FAILURE;
        }
        const boost::mpi::environment env(argc, argv, *level);
        // A test that asks for a level must get at least it, or it would not test what it says.
        if (boost::mpi::environment::thread_level() < *level) {
            std::fprintf(stderr, "wq_mpi_gtest_main: MPI provides thread level %d, %d was asked for\n",
                         static_cast<int>(boost::mpi::environment::thread_level()), static_cast<int>(*level));
            return EXIT_FAILURE;
        }
        try {
            return run_all_tests(argc, argv);
        } catch (const std::exception& error) {
            // Other ranks may wait in a collective for this one: end the whole job.
            std::fprintf(stderr, "wq_mpi_gtest_main: rank %d: %s\n", boost::mpi::communicator().rank(),
                         error.what());
            std::fflush(stderr);
            boost::mpi::environment::abort(EXIT_FAILURE);
        }
    } catch (const std::exception& error) {
        std::fprintf(stderr, "wq_mpi_gtest_main: %s\n", error.what());
    } catch (...) {
        std::fprintf(stderr, "wq_mpi_gtest_main: unknown exception\n");
    }
    return EXIT_FAILURE;
}
