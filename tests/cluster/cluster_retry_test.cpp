// Retries across nodes (Options::retries) over MPI on the emulated cluster (scripts/test-cluster):
// the first item each rank off rank 0's node computes fails, as on a node whose scratch disk is
// flaky; every strategy must retry those items on other ranks and still deliver every result, and
// rank 0's report must name exactly the failures, all of them on the other nodes (with the static
// strategies, one for each rank there). The test first checks that its ranks span at least two
// hosts, so it fails if the job ran on one.

#include <array>
#include <cctype>
#include <chrono>
#include <cstddef>
#include <functional>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <boost/mpi/collectives.hpp>
#include <boost/serialization/string.hpp>
#include <boost/serialization/vector.hpp>
#include <gtest/gtest.h>
#include <mpi.h>
#include <shared_transport.hpp>
#include <wq_test_support.hpp>

#include <wq/wq.hpp>

#include "strategy_cases.hpp"

namespace {

constexpr std::size_t kItems = 120;

double value_of(std::size_t item) { return 0.25 * static_cast<double>(item) + 3.0; }

std::string this_host() {
    std::array<char, MPI_MAX_PROCESSOR_NAME> name{};
    int length = 0;
    MPI_Get_processor_name(name.data(), &length);
    return {name.data(), static_cast<std::size_t>(length)};
}

/// Every rank's host, indexed by rank, on every rank.
std::vector<std::string> hosts_of_ranks() {
    std::vector<std::string> hosts;
    boost::mpi::all_gather(wq::test::world(), this_host(), hosts);
    return hosts;
}

class ClusterRetryTest : public testing::TestWithParam<wq::test::Case> {};

TEST(ClusterHostsTest, the_ranks_span_at_least_two_hosts) {
    const std::vector<std::string> hosts = hosts_of_ranks();
    EXPECT_GE(std::set<std::string>(hosts.begin(), hosts.end()).size(), 2U)
        << "every rank ran on " << hosts.front() << ": the job did not cross nodes";
}

TEST_P(ClusterRetryTest, the_first_item_of_each_rank_off_rank_0s_node_fails_and_is_computed_elsewhere) {
    const std::vector<std::string> hosts = hosts_of_ranks();
    const int rank = wq::test::world_rank();
    const bool flaky = hosts[static_cast<std::size_t>(rank)] != hosts.front();
    std::set<int> flaky_ranks;
    for (std::size_t r = 0; r < hosts.size(); ++r) {
        if (hosts[r] != hosts.front())
            flaky_ranks.insert(static_cast<int>(r));
    }
    ASSERT_FALSE(flaky_ranks.empty()) << "every rank is on rank 0's node " << hosts.front();

    wq::Options options;
    options.strategy = GetParam().strategy;
    options.chunk = GetParam().chunk;
    options.retries = 2;
    bool failed_once = false;  // this rank's first item fails, if the rank is on another node
    wq::RunReport report;
    const std::vector<double> values = wq::map(
        wq::test::shared_transport(), kItems,
        [&](std::size_t item) {
            if (flaky && !failed_once) {
                failed_once = true;
                throw std::runtime_error("scratch disk of " + hosts[static_cast<std::size_t>(rank)] +
                                         " is gone");
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
            return value_of(item);
        },
        options, &report);

    // Whether a flaky rank got any item at all depends on the strategy and timing; those that did
    // failed exactly once.
    const int my_failures = failed_once ? 1 : 0;
    const int failures = boost::mpi::all_reduce(wq::test::world(), my_failures, std::plus<>());
    // The static strategies give every rank its share, so the failures are sure to happen there; a
    // dynamic strategy may legally let rank 0 take every item (the 1 ms per item makes that unlikely).
    if (options.strategy == "static_block" || options.strategy == "static_cyclic") {
        EXPECT_EQ(failures, static_cast<int>(flaky_ranks.size())) << "a flaky rank computed nothing";
    }
    if (rank != 0)
        return;
    ASSERT_EQ(values.size(), kItems);
    for (std::size_t item = 0; item < kItems; ++item)
        ASSERT_EQ(values[item], value_of(item)) << "item " << item;
    ASSERT_EQ(static_cast<int>(report.retries.size()), failures);
    // An item may fail on two ranks (its retry can land on another rank's first item), never twice
    // on one: a retry goes to another rank than the one that failed.
    std::set<std::pair<std::size_t, int>> item_and_rank;
    for (const wq::RetriedItem& retried : report.retries) {
        EXPECT_TRUE(flaky_ranks.contains(retried.rank))
            << "item " << retried.item << " failed on rank " << retried.rank << ", which is on rank 0's node";
        EXPECT_NE(retried.error.find("scratch disk of"), std::string::npos) << retried.error;
        EXPECT_TRUE(item_and_rank.emplace(retried.item, retried.rank).second)
            << "item " << retried.item << " failed twice on rank " << retried.rank;
    }
}

INSTANTIATE_TEST_SUITE_P(EveryStrategy, ClusterRetryTest,
                         testing::ValuesIn(wq::test::strategy_cases({"ss", "fac2"})),
                         [](const testing::TestParamInfo<wq::test::Case>& case_info) {
                             std::string name = case_info.param.strategy + "_" + case_info.param.chunk;
                             for (char& c : name) {
                                 if (!std::isalnum(static_cast<unsigned char>(c)))
                                     c = '_';
                             }
                             return name;
                         });

}  // namespace
