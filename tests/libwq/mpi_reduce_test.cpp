// wq::reduce and wq::map_local over the Boost.MPI transport, at 1, 2, 3 and 4 ranks (CMakeLists.txt):
// a floating-point sum over 10^6 items has the bits of a serial loop with the same block grouping for
// every strategy (and not those of a plain left-to-right sum); ranks that disagree on the block size
// fail on every rank; map_local's items reach exactly one rank's sink once and no result byte travels.

#include <algorithm>
#include <bit>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <boost/mpi/collectives.hpp>
#include <gtest/gtest.h>
#include <shared_transport.hpp>
#include <wq_test_support.hpp>

#include <wq/wq.hpp>

#include "reduce_reference.hpp"
#include "strategy_cases.hpp"

namespace {

using wq::test::bits;
using wq::test::blocked_sum;
using wq::test::kMillion;
using wq::test::naive_sum;
using wq::test::term;

// "strategy/chunk P=ranks", for failure messages.
std::string describe(const std::string& strategy, const std::string& chunk) {
    std::string text = strategy;
    text += "/";
    text += chunk;
    text += " P=";
    text += std::to_string(wq::test::world_size());
    return text;
}

std::vector<wq::test::Case> strategy_and_policies() {
    return wq::test::strategy_cases({"ss", "gss", "fac2", "af"});
}

TEST(MpiReduceTest, float_sum_of_a_million_items_has_the_serial_blocked_bits_for_every_strategy) {
    const std::uint64_t expected = bits(blocked_sum(kMillion, 1024));
    ASSERT_NE(expected, bits(naive_sum(kMillion))) << "the test sum must depend on the grouping";
    wq::MpiTransport& transport = wq::test::shared_transport();
    for (const auto& [strategy, chunk] : strategy_and_policies()) {
        wq::Options options;
        options.strategy = strategy;
        options.chunk = chunk;
        wq::RunReport report;
        const std::optional<double> sum =
            wq::reduce(transport, kMillion, term, 0.0, std::plus<>{}, options, &report);
        const std::string where = describe(strategy, chunk);
        if (wq::test::world_rank() != 0) {
            EXPECT_FALSE(sum.has_value()) << where;
            continue;
        }
        ASSERT_TRUE(sum.has_value()) << where;
        EXPECT_EQ(bits(*sum), expected) << where << ": got " << *sum;
        std::uint64_t bytes = 0;
        std::uint64_t copies = 0;  // Options::reissue: blocks handed out again, whose values travel twice
        for (const auto& rank : report.ranks) {
            bytes += rank.result_bytes;
            copies += rank.reissued_items;
        }
        EXPECT_GE(bytes, (kMillion + 1023) / 1024 * sizeof(double)) << where << ": every block's value";
        EXPECT_LE(bytes, ((kMillion + 1023) / 1024 + copies) * sizeof(double))
            << where << ": only the blocks' values travel";
    }
}

TEST(MpiReduceTest, ranks_with_different_block_sizes_fail_with_a_config_error_on_every_rank) {
    WQ_REQUIRE_RANKS(2);
    wq::MpiTransport& transport = wq::test::shared_transport();
    std::string caught;
    try {
        const wq::BlockItems block{wq::test::world_rank() == 1 ? 1000U : 1024U};  // as many blocks
        (void)wq::reduce(transport, 1000, block, term, 0.0, std::plus<>{});
    } catch (const wq::ConfigError& e) {
        caught = e.what();
    }
    EXPECT_NE(caught.find("different configurations"), std::string::npos) << "'" << caught << "'";
    EXPECT_NE(caught.find("blocks of 1000"), std::string::npos) << caught;
}

TEST(MpiMapLocalTest, every_item_reaches_one_rank_once_and_no_result_byte_travels) {
    const boost::mpi::communicator world;
    wq::MpiTransport& transport = wq::test::shared_transport();
    const std::size_t items = 5000;
    for (const auto& [strategy, chunk] : strategy_and_policies()) {
        wq::Options options;
        options.strategy = strategy;
        options.chunk = chunk;
        std::vector<int> calls(items, 0);
        std::size_t mine = 0;
        std::size_t wrong = 0;
        const wq::RunReport report = wq::map_local(
            transport, items, [](std::size_t item) { return std::vector<double>(64, double(item)); },
            [&](std::size_t item, std::vector<double>&& row) {
                ++calls[item];
                ++mine;
                if (row.size() != 64 || row[63] != double(item))
                    ++wrong;
            },
            options);
        const std::string where = describe(strategy, chunk);
        EXPECT_EQ(wrong, 0U) << where;
        std::vector<int> total(items, 0);
        boost::mpi::reduce(world, calls.data(), static_cast<int>(items), total.data(), std::plus<>(), 0);
        std::vector<std::size_t> per_rank;
        boost::mpi::gather(world, mine, per_rank, 0);
        if (world.rank() != 0)
            continue;
        for (std::size_t item = 0; item < items; ++item)
            ASSERT_EQ(total[item], 1) << where << " item " << item;
        ASSERT_EQ(report.ranks.size(), static_cast<std::size_t>(world.size())) << where;
        for (const auto& rank : report.ranks) {
            EXPECT_EQ(rank.result_bytes, 0U) << where << " rank " << rank.rank;
            EXPECT_EQ(rank.items, per_rank[static_cast<std::size_t>(rank.rank)])
                << where << ": rank " << rank.rank << "'s sink took the items it computed";
        }
    }
}

}  // namespace
