// wq::Loop on the in-process transport: every strategy and chunk policy at 1-4 ranks, with and
// without a coordinator thread, delivers each item's result once and the serial results in their
// slots; ranges failed with fail() are given out again (retries) or end the run on every rank; a
// resumed journal's items are never given out; groups; misuse of the calls is refused with a
// sentence, and a Loop destroyed in the middle ends the run instead of hanging the others.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include <wq/loop.hpp>
#include <wq/wq.hpp>

#include "strategy_cases.hpp"

namespace {

constexpr std::size_t kItems = 300;

// The result of item i: a pure function of i (splitmix64's finaliser), so any copy is the same.
std::uint64_t value_of(std::size_t item) {
    std::uint64_t z = item + 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30U)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27U)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31U);
}

std::vector<std::uint64_t> serial_values(std::size_t items) {
    std::vector<std::uint64_t> values(items);
    for (std::size_t i = 0; i < items; ++i)
        values[i] = value_of(i);
    return values;
}

// What the ranks of one loop saw: rank 0's results and sink calls per item, every rank's
// computations per item, and the first error text of each rank.
struct Outcome {
    std::vector<std::uint64_t> results = std::vector<std::uint64_t>(kItems, 0);
    std::vector<int> delivered = std::vector<int>(kItems, 0);
    std::vector<std::atomic<int>> computed = std::vector<std::atomic<int>>(kItems);
    std::vector<std::string> errors = std::vector<std::string>(4);
    wq::RunReport report;
};

// Runs the loop on `ranks` in-process ranks; `fails(item, attempt)` says whether that attempt fails.
template <class Fails>
void run_loop(int ranks, bool threads, const wq::Options& options, Outcome& out, Fails fails) {
    std::mutex attempts_mutex;
    std::vector<int> attempts(kItems, 0);
    wq::run_in_process(
        ranks,
        [&](wq::Transport& transport) {
            try {
                wq::Loop loop;
                loop.begin(
                    transport, kItems, sizeof(std::uint64_t),
                    [&](wq::Range range, std::span<const std::byte> bytes) {
                        std::memcpy(out.results.data() + range.first, bytes.data(), bytes.size());
                        for (std::size_t i = range.first; i < range.end(); ++i)
                            ++out.delivered[i];
                    },
                    options);
                while (auto range = loop.next()) {
                    std::vector<std::uint64_t> values;
                    bool failed = false;
                    for (std::size_t i = range->first; i < range->end(); ++i) {
                        int attempt = 0;
                        {
                            const std::lock_guard lock(attempts_mutex);
                            attempt = attempts[i]++;
                        }
                        ++out.computed[i];
                        if (fails(i, attempt)) {
                            failed = true;
                            break;
                        }
                        values.push_back(value_of(i));
                    }
                    if (failed)
                        loop.fail(*range, "item refused in range " + std::to_string(range->first));
                    else
                        loop.done(*range, std::span<const std::uint64_t>(values));
                }
                wq::RunReport report = loop.finish();
                if (transport.rank() == 0)
                    out.report = std::move(report);
            } catch (const std::exception& e) {
                out.errors[static_cast<std::size_t>(transport.rank())] = e.what();
            }
        },
        threads);
}

std::string describe(const wq::test::Case& c, int ranks, bool threads) {
    return c.strategy + "/" + c.chunk + " P=" + std::to_string(ranks) + (threads ? " thread" : " inline");
}

class LoopStrategy : public ::testing::TestWithParam<wq::test::Case> {};

TEST_P(LoopStrategy, every_item_reaches_rank_0_once_with_the_serial_result_at_1_to_4_ranks) {
    const std::vector<std::uint64_t> expected = serial_values(kItems);
    for (const bool threads : {true, false}) {
        for (int ranks = 1; ranks <= 4; ++ranks) {
            wq::Options options;
            options.strategy = GetParam().strategy;
            options.chunk = GetParam().chunk;
            Outcome out;
            run_loop(ranks, threads, options, out, [](std::size_t, int) { return false; });
            const std::string where = describe(GetParam(), ranks, threads);
            for (const std::string& error : out.errors)
                ASSERT_EQ(error, "") << where;
            EXPECT_EQ(out.results, expected) << where;
            EXPECT_EQ(std::count(out.delivered.begin(), out.delivered.end(), 1), static_cast<long>(kItems))
                << where;
            std::size_t items = 0;
            for (const wq::RankStats& stats : out.report.ranks)
                items += stats.items;
            EXPECT_GE(items, kItems) << where << ": the ranks' statistics count the loop's items";
            EXPECT_EQ(out.report.coordinator,
                      ranks >= 1 && threads ? wq::CoordinatorMode::thread : wq::CoordinatorMode::inline_)
                << where;
        }
    }
}

TEST_P(LoopStrategy, a_failed_range_is_given_out_again_and_its_items_delivered_once) {
    const std::vector<std::uint64_t> expected = serial_values(kItems);
    wq::Options options;
    options.strategy = GetParam().strategy;
    options.chunk = GetParam().chunk;
    options.retries = 2;
    options.reissue = false;  // the attempts are counted: a copy (Options::reissue) would add one
    Outcome out;
    // Item 77's first attempt fails, and item 201's first two.
    run_loop(3, true, options, out, [](std::size_t item, int attempt) {
        return (item == 77 && attempt == 0) || (item == 201 && attempt < 2);
    });
    const std::string where = describe(GetParam(), 3, true);
    for (const std::string& error : out.errors)
        ASSERT_EQ(error, "") << where;
    EXPECT_EQ(out.results, expected) << where;
    EXPECT_EQ(std::count(out.delivered.begin(), out.delivered.end(), 1), static_cast<long>(kItems)) << where;
    EXPECT_EQ(out.computed[77].load(), 2) << where;
    EXPECT_EQ(out.computed[201].load(), 3) << where;
    ASSERT_EQ(out.report.retries.size(), 3U) << where;
    EXPECT_NE(out.report.retries[0].error.find("item refused in range"), std::string::npos) << where;
}

INSTANTIATE_TEST_SUITE_P(AllStrategies, LoopStrategy,
                         ::testing::ValuesIn(wq::test::strategy_cases({"ss", "fixed:7", "gss", "fac2",
                                                                       "af"})),
                         wq::test::case_name);

TEST(LoopTest, a_failed_range_without_retries_ends_the_run_with_its_message_on_every_rank) {
    for (const bool threads : {true, false}) {
        Outcome out;
        run_loop(3, threads, wq::Options{}, out, [](std::size_t item, int) { return item == 150; });
        EXPECT_NE(out.errors[0].find("item refused in range"), std::string::npos) << out.errors[0];
        EXPECT_NE(out.errors[1], "");
        EXPECT_NE(out.errors[2], "");
    }
}

TEST(LoopTest, groups_of_master_worker_deliver_every_item_once) {
    const std::vector<std::uint64_t> expected = serial_values(kItems);
    for (const char* mode : {"auto", "dedicated"}) {
        wq::Options options;
        options.group_size = 2;
        options.chunk = "fac2";
        options.coordinator = wq::parse_coordinator_mode(mode);
        Outcome out;
        run_loop(4, true, options, out, [](std::size_t, int) { return false; });
        for (const std::string& error : out.errors)
            ASSERT_EQ(error, "") << mode;
        EXPECT_EQ(out.results, expected) << mode;
        EXPECT_EQ(std::count(out.delivered.begin(), out.delivered.end(), 1), static_cast<long>(kItems))
            << mode;
    }
}

TEST(LoopTest, a_resumed_journal_replays_its_items_and_next_never_gives_them_out) {
    const std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("wq-loop-test-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    const std::string journal = (dir / "journal").string();
    wq::Options options;
    options.strategy = "static_cyclic";
    options.journal = journal;
    Outcome first;
    // The first run dies at item 200 (no retries): what reached rank 0 before is in the journal.
    run_loop(2, true, options, first, [](std::size_t item, int) { return item == 200; });
    ASSERT_NE(first.errors[0], "");
    const auto journaled =
        static_cast<std::size_t>(std::count(first.delivered.begin(), first.delivered.end(), 1));
    ASSERT_GT(journaled, 0U);

    options.resume = true;
    options.strategy = "work_stealing";
    Outcome resumed;
    run_loop(3, true, options, resumed, [](std::size_t, int) { return false; });
    for (const std::string& error : resumed.errors)
        ASSERT_EQ(error, "");
    EXPECT_EQ(resumed.results, serial_values(kItems));
    EXPECT_EQ(resumed.report.replayed_items, journaled);
    for (std::size_t i = 0; i < kItems; ++i) {
        EXPECT_EQ(resumed.delivered[i], 1) << "item " << i;
        if (first.delivered[i] == 1) {
            EXPECT_EQ(resumed.computed[i].load(), 0) << "item " << i << " was replayed, yet given out";
        }
    }
    std::filesystem::remove_all(dir);
}

TEST(LoopTest, begin_into_puts_results_in_their_slots_and_costs_are_recorded_per_item) {
    wq::run_in_process(2, [](wq::Transport& transport) {
        std::vector<double> out(transport.rank() == 0 ? 50 : 0);
        wq::Options options;
        options.record_costs = true;
        wq::Loop loop;
        loop.begin_into(transport, 50, std::span<double>(out), options);
        while (auto range = loop.next()) {
            EXPECT_EQ(range->count, 1U) << "record_costs times each item alone";
            const double value = static_cast<double>(range->first) * 0.5;
            loop.done(*range, std::span<const double>(&value, 1));
        }
        const wq::RunReport report = loop.finish();
        if (transport.rank() == 0) {
            for (std::size_t i = 0; i < 50; ++i)
                EXPECT_EQ(out[i], static_cast<double>(i) * 0.5);
            EXPECT_EQ(report.costs.size(), 50U);
        }
    });
}

// A loop without results keeps them on the ranks that compute them, so a copy would count twice
// there: with Options::reissue on and rank 0 slow (its items sleep, so the others go idle while it
// still holds work, which is when copies are handed out), each item is still given to one rank.
// The same loops with results do get copies (the check that rank 0 was slow enough for them; over
// all strategies, so that one strategy's timing on a busy machine cannot fail it).
TEST(LoopTest, a_loop_without_results_gives_each_item_to_one_rank_even_with_reissue_on) {
    std::size_t copies_with_results = 0;
    for (const char* strategy : {"static_cyclic", "static_block", "random", "work_stealing"}) {
        for (const bool with_results : {false, true}) {
            constexpr std::size_t kLoopItems = 120;
            std::vector<std::atomic<int>> computed(kLoopItems);
            std::atomic<std::size_t> reissued{0};
            wq::run_in_process(3, [&](wq::Transport& transport) {
                wq::Options options;
                options.strategy = strategy;
                options.reissue = true;
                wq::Loop loop;
                if (with_results)
                    loop.begin(transport, kLoopItems, sizeof(std::uint64_t), wq::LoopSink{}, options);
                else
                    loop.begin(transport, kLoopItems, options);
                while (auto range = loop.next()) {
                    std::vector<std::uint64_t> values;
                    for (std::size_t i = range->first; i < range->end(); ++i) {
                        if (transport.rank() == 0)
                            std::this_thread::sleep_for(std::chrono::milliseconds(2));
                        ++computed[i];
                        values.push_back(value_of(i));
                    }
                    if (with_results)
                        loop.done(*range, std::span<const std::uint64_t>(values));
                    else
                        loop.done(*range);
                }
                const wq::RunReport report = loop.finish();
                if (transport.rank() == 0) {
                    for (const wq::RankStats& stats : report.ranks)
                        reissued += stats.reissued_items;
                }
            });
            const std::string where = std::string(strategy) + (with_results ? " with results" : " without");
            if (with_results) {
                copies_with_results += reissued.load();
                continue;
            }
            EXPECT_EQ(reissued.load(), 0U) << where;
            for (std::size_t i = 0; i < kLoopItems; ++i)
                ASSERT_EQ(computed[i].load(), 1) << where << " item " << i;
        }
    }
    EXPECT_GT(copies_with_results, 0U) << "rank 0 was not slow enough for copies with results either";
}

TEST(LoopTest, misuse_of_the_calls_is_refused_with_a_sentence) {
    wq::run_in_process(1, [](wq::Transport& transport) {
        wq::Loop loop;
        EXPECT_THROW((void)loop.next(), wq::Error);
        EXPECT_THROW((void)loop.finish(), wq::Error);
        loop.begin(transport, 10, 4, {}, wq::Options{});
        EXPECT_THROW(loop.begin(transport, 10), wq::Error) << "a loop is active";
        const std::optional<wq::Range> range = loop.next();
        ASSERT_TRUE(range);
        EXPECT_THROW((void)loop.next(), wq::Error) << "the range is not reported yet";
        EXPECT_THROW((void)loop.finish(), wq::Error) << "the range is not reported yet";
        EXPECT_THROW(loop.done(wq::Range{range->first + 1, range->count}), wq::Error) << "another range";
        try {
            loop.done(*range);  // no bytes, but 4 per item are needed
            ADD_FAILURE() << "done() took no results for a loop with results";
        } catch (const wq::Error& e) {
            EXPECT_NE(std::string(e.what()).find("4 per item"), std::string::npos) << e.what();
        }
        std::vector<std::byte> bytes(range->count * 4);
        loop.done(*range, bytes);
        while (auto more = loop.next())
            loop.done(*more, std::vector<std::byte>(more->count * 4));
        (void)loop.finish();
        EXPECT_FALSE(loop.active());
        EXPECT_THROW((void)loop.next(), wq::Error) << "finished";
    });
}

TEST(LoopTest, bad_options_are_a_config_error_from_begin_on_every_rank) {
    std::atomic<int> refused{0};
    wq::run_in_process(3, [&](wq::Transport& transport) {
        wq::Options options;
        options.strategy = "no_such_strategy";
        wq::Loop loop;
        try {
            loop.begin(transport, 10, options);
        } catch (const wq::ConfigError&) {
            ++refused;
        }
        EXPECT_FALSE(loop.active());
    });
    EXPECT_EQ(refused.load(), 3);
}

TEST(LoopTest, a_loop_left_in_the_middle_ends_the_run_on_the_other_ranks_instead_of_hanging) {
    std::vector<std::string> errors(3);
    wq::run_in_process(3, [&](wq::Transport& transport) {
        try {
            wq::Loop loop;
            wq::Options options;
            // static_block with no copies, so that rank 1 surely gets a range: with
            // Options::reissue a rank slow to start may find its block already copied and done.
            options.strategy = "static_block";
            options.reissue = false;
            loop.begin(transport, 200, options);
            while (auto range = loop.next()) {
                if (transport.rank() == 1)
                    throw std::runtime_error("rank 1 gave up");
                loop.done(*range);
            }
            (void)loop.finish();
        } catch (const std::exception& e) {
            errors[static_cast<std::size_t>(transport.rank())] = e.what();
        }
    });
    EXPECT_EQ(errors[1], "rank 1 gave up");
    EXPECT_NE(errors[0].find("rank 1 left its loop before the end"), std::string::npos) << errors[0];
    EXPECT_NE(errors[2], "");
}

}  // namespace
