// wq::reduce and wq::map_local on the in-process transport (ranks as threads). reduce: a
// floating-point sum over 10^6 items has the same bits as a serial loop with the same block grouping,
// for every strategy, several chunk policies, 1-4 ranks and every coordinator placement, and not the
// bits of a plain left-to-right sum; no items, fewer items than a block, range bodies, a
// non-commutative combine, a throwing body, and ranks that disagree on the items or the block size.
// map_local: every item reaches exactly one sink once, on the rank and thread that computed it, in
// item order within its chunk, and no result byte travels.

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <mutex>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <boost/serialization/string.hpp>
#include <gtest/gtest.h>

#include <wq/wq.hpp>

#include "reduce_reference.hpp"
#include "strategy_cases.hpp"

namespace {

using wq::test::bits;
using wq::test::blocked_sum;
using wq::test::kMillion;
using wq::test::naive_sum;
using wq::test::term;

using wq::test::Case;
using wq::test::case_name;

std::vector<Case> all_cases() {
    return wq::test::strategy_cases(
        {"ss", "fixed:7", "mfsc", "gss", "tss", "fac2", "awf", "awf-b", "awf-d", "awf-e", "af"});
}

// Where the coordinator runs, and whether the transport allows a second thread.
struct Placement {
    wq::CoordinatorMode mode;
    bool threads;
};

const std::array<Placement, 3> kPlacements = {
    {{wq::CoordinatorMode::thread, true},
     {wq::CoordinatorMode::automatic, false},  // inline: one thread only
     {wq::CoordinatorMode::dedicated, true}}};

std::string describe(const Case& c, int ranks, const Placement& placement) {
    return c.strategy + "/" + c.chunk + " P=" + std::to_string(ranks) + " coordinator " +
           std::string(wq::coordinator_mode_name(placement.mode)) +
           (placement.threads ? "" : " (one thread)");
}

wq::Options options_of(const Case& c, wq::CoordinatorMode mode = wq::CoordinatorMode::automatic) {
    wq::Options options;
    options.strategy = c.strategy;
    options.chunk = c.chunk;
    options.coordinator = mode;
    return options;
}

// Runs a reduce of `items` terms at `ranks` ranks; returns rank 0's result and report.
struct Reduced {
    std::optional<double> sum;
    wq::RunReport report;
};
Reduced reduce_terms(const Case& c, int ranks, std::size_t items, wq::BlockItems block,
                     Placement placement = kPlacements[0]) {
    Reduced out;
    std::atomic<int> others_with_a_result{0};
    wq::run_in_process(
        ranks,
        [&](wq::Transport& transport) {
            wq::RunReport report;
            const auto sum = wq::reduce(transport, items, block, term, 0.0, std::plus<>{},
                                        options_of(c, placement.mode), &report);
            if (transport.rank() == 0) {
                out.sum = sum;
                out.report = std::move(report);
            } else if (sum) {
                others_with_a_result.fetch_add(1);
            }
        },
        placement.threads);
    EXPECT_EQ(others_with_a_result.load(), 0) << "only rank 0 gets the result";
    return out;
}

TEST(ReduceTest, the_test_sum_depends_on_the_grouping) {
    // Without this, the bit-identity below would not show that the grouping is fixed.
    EXPECT_NE(bits(blocked_sum(kMillion, 1024)), bits(naive_sum(kMillion)));
    EXPECT_NE(bits(blocked_sum(kMillion, 1024)), bits(blocked_sum(kMillion, 1000)));
    EXPECT_NE(bits(blocked_sum(kMillion, 1024)), bits(blocked_sum(kMillion, 4096)));
    EXPECT_NEAR(blocked_sum(kMillion, 1024), naive_sum(kMillion), 1e-12);
}

class ReduceStrategy : public ::testing::TestWithParam<Case> {};

TEST_P(ReduceStrategy, float_sum_of_a_million_items_has_the_serial_blocked_bits_at_1_to_4_ranks) {
    const std::uint64_t expected = bits(blocked_sum(kMillion, 1024));
    for (int ranks = 1; ranks <= 4; ++ranks) {
        const Reduced r = reduce_terms(GetParam(), ranks, kMillion, wq::BlockItems{});
        const std::string where = describe(GetParam(), ranks, kPlacements[0]);
        ASSERT_TRUE(r.sum.has_value()) << where;
        EXPECT_EQ(bits(*r.sum), expected) << where << ": got " << *r.sum;
        EXPECT_NE(bits(*r.sum), bits(naive_sum(kMillion))) << where;
    }
}

TEST_P(ReduceStrategy, same_bits_with_the_coordinator_inline_and_dedicated) {
    const std::uint64_t expected = bits(blocked_sum(200'000, 1024));
    for (const Placement& placement : {kPlacements[1], kPlacements[2]}) {
        for (int ranks : {2, 3, 4}) {
            const Reduced r = reduce_terms(GetParam(), ranks, 200'000, wq::BlockItems{}, placement);
            ASSERT_TRUE(r.sum.has_value()) << describe(GetParam(), ranks, placement);
            EXPECT_EQ(bits(*r.sum), expected) << describe(GetParam(), ranks, placement);
        }
    }
}

TEST_P(ReduceStrategy, no_items_give_the_identity) {
    for (int ranks = 1; ranks <= 3; ++ranks) {
        std::optional<double> sum;
        std::optional<double> max;
        wq::RunReport report;
        wq::run_in_process(ranks, [&](wq::Transport& transport) {
            const auto options = options_of(GetParam());
            wq::RunReport mine;
            const auto s = wq::reduce(transport, 0, term, 0.5, std::plus<>{}, options, &mine);
            const auto m = wq::reduce(
                transport, 0, term, -std::numeric_limits<double>::infinity(),
                [](double a, double b) { return std::max(a, b); }, options);
            if (transport.rank() == 0) {
                sum = s;
                max = m;
                report = std::move(mine);
            }
        });
        ASSERT_TRUE(sum && max) << GetParam().strategy << " P=" << ranks;
        EXPECT_EQ(bits(*sum), bits(0.5));
        EXPECT_EQ(*max, -std::numeric_limits<double>::infinity());
        for (const auto& rank : report.ranks)
            EXPECT_EQ(rank.result_bytes, 0U);
    }
}

TEST_P(ReduceStrategy, fewer_items_than_a_block_are_one_left_fold) {
    for (int ranks = 1; ranks <= 4; ++ranks) {
        const Reduced r = reduce_terms(GetParam(), ranks, 100, wq::BlockItems{});
        ASSERT_TRUE(r.sum.has_value());
        EXPECT_EQ(bits(*r.sum), bits(naive_sum(100))) << describe(GetParam(), ranks, kPlacements[0]);
        std::size_t blocks = 0;
        for (const auto& rank : r.report.ranks)
            blocks += rank.items - rank.duplicate_items;  // a copy (Options::reissue) counts once
        EXPECT_EQ(blocks, 1U) << "the run's items are the blocks";
    }
}

TEST_P(ReduceStrategy, a_range_body_gives_the_same_bits) {
    const std::uint64_t expected = bits(blocked_sum(kMillion, 1024));
    for (int ranks : {1, 3, 4}) {
        std::optional<double> sum;
        wq::run_in_process(ranks, [&](wq::Transport& transport) {
            const auto s = wq::reduce(
                transport, kMillion,
                [](wq::Range range) {
                    std::vector<double> terms(range.count);
                    for (std::size_t k = 0; k < range.count; ++k)
                        terms[k] = term(range.first + k);
                    return terms;
                },
                0.0, std::plus<>{}, options_of(GetParam()));
            if (transport.rank() == 0)
                sum = s;
        });
        ASSERT_TRUE(sum.has_value());
        EXPECT_EQ(bits(*sum), expected) << describe(GetParam(), ranks, kPlacements[0]);
    }
}

// Concatenation is associative but not commutative: the result shows every block folded in order.
TEST_P(ReduceStrategy, a_non_commutative_combine_keeps_the_item_order) {
    std::string expected;
    for (std::size_t item = 0; item < 5000; ++item)
        expected += std::to_string(item) + ",";
    for (int ranks : {1, 2, 3, 4}) {
        std::optional<std::string> text;
        wq::run_in_process(ranks, [&](wq::Transport& transport) {
            auto t = wq::reduce(
                transport, 5000, wq::BlockItems{37},
                [](std::size_t item) { return std::to_string(item) + ","; }, std::string{},
                [](std::string a, const std::string& b) { return std::move(a) + b; }, options_of(GetParam()));
            if (transport.rank() == 0)
                text = std::move(t);
        });
        ASSERT_TRUE(text.has_value());
        EXPECT_EQ(*text, expected) << describe(GetParam(), ranks, kPlacements[0]);
    }
}

TEST_P(ReduceStrategy, a_throwing_body_ends_the_run_on_every_rank) {
    std::vector<std::string> messages(3);
    std::vector<int> kinds(3, 0);  // 1 RemoteError, 2 AbortedError
    wq::run_in_process(3, [&](wq::Transport& transport) {
        const auto rank = static_cast<std::size_t>(transport.rank());
        try {
            (void)wq::reduce(
                transport, kMillion,
                [](std::size_t item) {
                    if (item == 654'321)
                        throw std::runtime_error("item 654321 is cursed");
                    return term(item);
                },
                0.0, std::plus<>{}, options_of(GetParam()));
        } catch (const wq::RemoteError& e) {
            kinds[rank] = 1;
            messages[rank] = e.what();
        } catch (const wq::AbortedError& e) {
            kinds[rank] = 2;
            messages[rank] = e.what();
        }
    });
    EXPECT_EQ(kinds[0], 1) << messages[0];
    for (std::size_t rank = 0; rank < 3; ++rank) {
        if (rank > 0) {
            EXPECT_EQ(kinds[rank], 2) << "rank " << rank << ": " << messages[rank];
        }
        EXPECT_NE(messages[rank].find("item 654321 is cursed"), std::string::npos) << messages[rank];
    }
}

INSTANTIATE_TEST_SUITE_P(AllStrategies, ReduceStrategy, ::testing::ValuesIn(all_cases()), case_name);

TEST(ReduceTest, block_sizes_from_one_item_to_more_than_all) {
    const std::size_t items = 100'000;
    for (std::size_t block :
         {std::size_t{1}, std::size_t{7}, std::size_t{1000}, std::size_t{4096}, items, 2 * items}) {
        for (const Case& c : {Case{"master_worker", "fac2"}, Case{"work_stealing", "fac2"}}) {
            const Reduced r = reduce_terms(c, 3, items, wq::BlockItems{block});
            ASSERT_TRUE(r.sum.has_value());
            EXPECT_EQ(bits(*r.sum), bits(blocked_sum(items, block)))
                << describe(c, 3, kPlacements[0]) << " block " << block;
        }
    }
}

TEST(ReduceTest, only_the_blocks_values_travel_to_rank_0) {
    const Reduced r = reduce_terms({"master_worker", "gss"}, 4, kMillion, wq::BlockItems{});
    const std::size_t blocks = (kMillion + 1023) / 1024;
    std::uint64_t bytes = 0;
    std::size_t items = 0;
    for (const auto& rank : r.report.ranks) {
        bytes += rank.result_bytes;
        items += rank.items;
    }
    EXPECT_EQ(items, blocks);
    EXPECT_EQ(bytes, blocks * sizeof(double));
}

TEST(ReduceTest, progress_counts_blocks_through_the_callers_callable) {
    std::atomic<std::size_t> last_total{0};
    std::atomic<int> calls{0};
    wq::run_in_process(2, [&](wq::Transport& transport) {
        wq::Options options;
        options.progress_interval_s = 0.0;
        options.on_progress = [&](std::size_t, std::size_t total) {
            calls.fetch_add(1);
            last_total = total;
        };
        (void)wq::reduce(transport, 10'000, wq::BlockItems{100}, term, 0.0, std::plus<>{}, options);
    });
    EXPECT_GT(calls.load(), 0);
    EXPECT_EQ(last_total.load(), 100U);
}

// Runs `call` on every rank; returns each rank's ConfigError text ("" if it threw none).
template <class Call>
std::vector<std::string> config_errors(int ranks, Call call) {
    std::vector<std::string> errors(static_cast<std::size_t>(ranks));
    wq::run_in_process(ranks, [&](wq::Transport& transport) {
        try {
            call(transport);
        } catch (const wq::ConfigError& e) {
            errors[static_cast<std::size_t>(transport.rank())] = e.what();
        }
    });
    return errors;
}

TEST(ReduceTest, ranks_with_different_block_sizes_fail_with_a_config_error_on_every_rank) {
    for (std::size_t odd_block : {std::size_t{512}, std::size_t{1000}}) {  // other or the same block count
        const auto errors = config_errors(3, [&](wq::Transport& transport) {
            const wq::BlockItems block{transport.rank() == 1 ? odd_block : 1024};
            (void)wq::reduce(transport, 1000, block, term, 0.0, std::plus<>{});
        });
        for (std::size_t rank = 0; rank < errors.size(); ++rank) {
            EXPECT_NE(errors[rank].find("wq::reduce of 1000 items in blocks of"), std::string::npos)
                << "block " << odd_block << " rank " << rank << ": '" << errors[rank] << "'";
            EXPECT_NE(errors[rank].find("different configurations"), std::string::npos) << errors[rank];
        }
    }
}

TEST(ReduceTest, ranks_with_different_item_counts_in_as_many_blocks_fail_with_a_config_error) {
    const auto errors = config_errors(3, [&](wq::Transport& transport) {
        (void)wq::reduce(transport, transport.rank() == 2 ? 1001 : 1000, term, 0.0, std::plus<>{});
    });
    for (std::size_t rank = 0; rank < errors.size(); ++rank) {
        EXPECT_NE(errors[rank].find("1001 items"), std::string::npos)
            << "rank " << rank << ": " << errors[rank];
    }
}

TEST(ReduceTest, blocks_of_no_items_are_a_config_error_on_every_rank) {
    const auto errors = config_errors(3, [&](wq::Transport& transport) {
        (void)wq::reduce(transport, 1000, wq::BlockItems{0}, term, 0.0, std::plus<>{});
    });
    for (const std::string& error : errors)
        EXPECT_EQ(error, "wq::reduce needs blocks of at least 1 item, not 0");
}

// --- map_local ---------------------------------------------------------------------------------

// What the sinks saw in one run.
struct LocalRun {
    std::vector<std::atomic<int>> calls;          // per item
    std::vector<std::atomic<int>> sink_rank;      // per item: the rank whose sink took it
    std::vector<std::vector<std::size_t>> order;  // per rank: the items its sink took, in order
    std::atomic<int> wrong_thread{0};
    std::atomic<int> wrong_value{0};
    wq::RunReport report;
    LocalRun(std::size_t items, int ranks)
        : calls(items), sink_rank(items), order(static_cast<std::size_t>(ranks)) {}
};

template <class Body>
void run_local(LocalRun& run, const Case& c, int ranks, std::size_t items, Placement placement, Body body) {
    wq::run_in_process(
        ranks,
        [&](wq::Transport& transport) {
            const int rank = transport.rank();
            const auto me = std::this_thread::get_id();
            auto& order = run.order[static_cast<std::size_t>(rank)];
            wq::Options options = options_of(c, placement.mode);
            options.trace = true;
            wq::RunReport report = wq::map_local(
                transport, items, body,
                [&](std::size_t item, std::uint64_t&& value) {
                    run.calls[item].fetch_add(1);
                    run.sink_rank[item] = rank;
                    order.push_back(item);
                    if (std::this_thread::get_id() != me)
                        run.wrong_thread.fetch_add(1);
                    if (value != item * 2654435761ULL)
                        run.wrong_value.fetch_add(1);
                },
                options);
            if (rank == 0)
                run.report = std::move(report);
        },
        placement.threads);
}

void check_local(LocalRun& run, const std::string& where, std::size_t items, int ranks, Placement placement) {
    EXPECT_EQ(run.wrong_thread.load(), 0) << where << ": a sink ran off its rank's calling thread";
    EXPECT_EQ(run.wrong_value.load(), 0) << where;
    for (std::size_t item = 0; item < items; ++item)
        ASSERT_EQ(run.calls[item].load(), 1) << where << " item " << item;
    ASSERT_EQ(run.report.ranks.size(), static_cast<std::size_t>(ranks)) << where;
    for (int rank = 0; rank < ranks; ++rank) {
        const auto& stats = run.report.ranks[static_cast<std::size_t>(rank)];
        EXPECT_EQ(stats.result_bytes, 0U) << where << " rank " << rank;
        EXPECT_EQ(stats.items, run.order[static_cast<std::size_t>(rank)].size()) << where << " rank " << rank;
    }
    if (placement.mode == wq::CoordinatorMode::dedicated) {
        EXPECT_TRUE(run.order[0].empty()) << where << ": a dedicated rank 0 computes nothing";
    }
    // Each chunk's items went to the sink of the rank that computed the chunk, in item order.
    std::vector<std::size_t> position(items);  // of each item in its sink's order
    for (const auto& order : run.order) {
        for (std::size_t k = 0; k < order.size(); ++k)
            position[order[k]] = k;
    }
    std::size_t covered = 0;
    for (const wq::TraceEvent& event : run.report.events) {
        if (event.kind != wq::TraceKind::chunk || event.count == 0)
            continue;
        covered += event.count;
        const auto& order = run.order[static_cast<std::size_t>(event.rank)];
        const std::size_t at = position[event.first];
        ASSERT_EQ(run.sink_rank[event.first].load(), event.rank) << where << " item " << event.first;
        ASSERT_LE(at + event.count, order.size()) << where;
        for (std::size_t k = 0; k < event.count; ++k)
            ASSERT_EQ(order[at + k], event.first + k) << where << " chunk at " << event.first;
    }
    EXPECT_EQ(covered, items) << where << ": the chunks cover every item once";
}

class MapLocalStrategy : public ::testing::TestWithParam<Case> {};

TEST_P(MapLocalStrategy, every_item_reaches_one_sink_once_on_the_rank_that_computed_it) {
    const std::size_t items = 2000;
    for (const Placement& placement : kPlacements) {
        for (int ranks = 1; ranks <= 4; ++ranks) {
            if (placement.mode == wq::CoordinatorMode::dedicated && ranks < 2)
                continue;
            LocalRun run(items, ranks);
            run_local(run, GetParam(), ranks, items, placement,
                      [](std::size_t item) { return std::uint64_t{item * 2654435761ULL}; });
            check_local(run, describe(GetParam(), ranks, placement), items, ranks, placement);
        }
    }
}

TEST_P(MapLocalStrategy, a_range_body_reaches_the_sinks_in_item_order) {
    const std::size_t items = 2000;
    for (int ranks : {1, 2, 3, 4}) {
        LocalRun run(items, ranks);
        run_local(run, GetParam(), ranks, items, kPlacements[0], [](wq::Range range) {
            std::vector<std::uint64_t> values(range.count);
            for (std::size_t k = 0; k < range.count; ++k)
                values[k] = (range.first + k) * 2654435761ULL;
            return values;
        });
        check_local(run, describe(GetParam(), ranks, kPlacements[0]) + " range body", items, ranks,
                    kPlacements[0]);
    }
}

INSTANTIATE_TEST_SUITE_P(AllStrategies, MapLocalStrategy, ::testing::ValuesIn(all_cases()), case_name);

TEST(MapLocalTest, large_results_stay_where_they_are_computed) {
    std::atomic<std::size_t> doubles{0};
    wq::RunReport report;
    wq::run_in_process(3, [&](wq::Transport& transport) {
        wq::RunReport mine = wq::map_local(
            transport, 300, [](std::size_t item) { return std::vector<double>(4096, double(item)); },
            [&](std::size_t, std::vector<double>&& row) { doubles.fetch_add(row.size()); });
        if (transport.rank() == 0)
            report = std::move(mine);
    });
    EXPECT_EQ(doubles.load(), 300U * 4096U);
    for (const auto& rank : report.ranks)
        EXPECT_EQ(rank.result_bytes, 0U) << "rank " << rank.rank;
}

TEST(MapLocalTest, a_throwing_sink_ends_the_run_on_every_rank) {
    std::vector<int> kinds(3, 0);  // 1 RemoteError, 2 AbortedError
    std::vector<std::string> messages(3);
    wq::run_in_process(3, [&](wq::Transport& transport) {
        const auto rank = static_cast<std::size_t>(transport.rank());
        try {
            (void)wq::map_local(
                transport, 1000, [](std::size_t item) { return item; },
                [](std::size_t item, std::size_t&&) {
                    if (item == 777)
                        throw std::runtime_error("no room for item 777");
                });
        } catch (const wq::RemoteError& e) {
            kinds[rank] = 1;
            messages[rank] = e.what();
        } catch (const wq::AbortedError& e) {
            kinds[rank] = 2;
            messages[rank] = e.what();
        }
    });
    EXPECT_EQ(kinds[0], 1);
    EXPECT_EQ(kinds[1], 2);
    EXPECT_EQ(kinds[2], 2);
    for (const std::string& message : messages)
        EXPECT_NE(message.find("no room for item 777"), std::string::npos) << message;
}

}  // namespace
