// Re-issue of outstanding work (Options::reissue) and runs that end without a silent rank
// (Options::silent_rank_s): a rank whose body stops in the middle of the run is overtaken by copies
// of what it held, every item reaches the sink once with its own value, the report names the rank
// left behind, the rank itself returns without error once it wakes, and the next run on the same
// transports is whole. The stop is forced (the body waits on a flag the test raises), so nothing
// here depends on timing; the silence bound only decides how soon the run may end.

#include <atomic>
#include <cctype>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <ostream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <wq/wq.hpp>

namespace {

using namespace std::chrono_literals;

std::uint64_t value_of(std::size_t item) { return item * 0x9e3779b97f4a7c15ULL + 7; }

// A flag one thread waits on until another raises it (or a bound passes, so that a bug fails the test
// instead of hanging it).
class Flag {
public:
    void raise() {
        const std::lock_guard lock(_mutex);
        _raised = true;
        _cv.notify_all();
    }
    bool wait_for(std::chrono::seconds bound) {
        std::unique_lock lock(_mutex);
        return _cv.wait_for(lock, bound, [&] { return _raised; });
    }

private:
    std::mutex _mutex;
    std::condition_variable _cv;
    bool _raised = false;
};

struct Case {
    std::string strategy;
    std::string chunk;
    wq::CoordinatorMode mode = wq::CoordinatorMode::automatic;
    int group_size = 0;
};

std::string describe(const Case& c, int ranks) {
    return c.strategy + (c.chunk.empty() ? "" : "/" + c.chunk) + " " +
           std::string(wq::coordinator_mode_name(c.mode)) +
           (c.group_size > 1 ? " groups of " + std::to_string(c.group_size) : "") +
           " P=" + std::to_string(ranks);
}

// GoogleTest's text for a case (its default would be the struct's bytes, pointers included).
void PrintTo(const Case& c, std::ostream* out) { *out << describe(c, 0); }

std::vector<Case> cases() {
    std::vector<Case> all;
    for (const auto& strategy : wq::strategy_names())
        all.push_back({strategy, "", wq::CoordinatorMode::automatic, 0});
    for (const char* chunk : {"fac2", "awf-c", "af"})
        all.push_back({"master_worker", chunk, wq::CoordinatorMode::automatic, 0});
    all.push_back({"master_worker", "ss", wq::CoordinatorMode::inline_, 0});
    all.push_back({"master_worker", "ss", wq::CoordinatorMode::dedicated, 0});
    all.push_back({"master_worker", "fac2", wq::CoordinatorMode::dedicated, 2});
    all.push_back({"work_stealing", "", wq::CoordinatorMode::inline_, 0});
    return all;
}

class ReissueStrategy : public ::testing::TestWithParam<Case> {};

// The last rank stops at its first item until rank 0's run has returned: rank 0 must get every item
// without it, and name it as left behind; then it wakes, returns without error, and a second run on
// the same transports delivers every item once again.
TEST_P(ReissueStrategy, a_stopped_rank_costs_only_its_share_and_the_next_run_is_whole) {
    const Case c = GetParam();
    for (int ranks : {2, 3, 4}) {
        if (c.group_size > 1 && ranks < 4)
            continue;
        if (c.mode == wq::CoordinatorMode::dedicated && ranks < 3)
            continue;  // the stopped rank would be the only one computing
        const std::string where = describe(c, ranks);
        constexpr std::size_t kItems = 120;
        const int stopped = ranks - 1;
        Flag wake;
        std::atomic<bool> stopped_once{false};
        std::vector<int> delivered(kItems, 0), delivered_again(kItems, 0);
        std::vector<std::uint64_t> slots(kItems, 0);
        wq::RunReport first, again, stopped_report;
        std::vector<std::string> errors(static_cast<std::size_t>(ranks));
        std::atomic<bool> woke_in_time{true};
        wq::run_in_process(ranks, [&](wq::Transport& transport) {
            wq::Options options;
            options.strategy = c.strategy;
            if (!c.chunk.empty())
                options.chunk = c.chunk;
            options.coordinator = c.mode;
            options.group_size = c.group_size;
            options.silent_rank_s = 0.2;
            const int rank = transport.rank();
            try {
                wq::RunReport report = wq::map_to(
                    transport, kItems,
                    [&](std::size_t item) {
                        if (rank == stopped && !stopped_once.exchange(true)) {
                            if (!wake.wait_for(60s))  // the run must end without us first
                                woke_in_time = false;
                        }
                        std::this_thread::sleep_for(200us);
                        return value_of(item);
                    },
                    [&](std::size_t item, std::uint64_t&& value) {
                        ++delivered[item];
                        slots[item] = value;
                    },
                    options);
                if (rank == 0) {
                    first = report;
                    wake.raise();
                }
                if (rank == stopped)
                    stopped_report = report;
                // The next run on the same transports, everyone answering.
                report = wq::map_to(
                    transport, kItems, [](std::size_t item) { return value_of(item); },
                    [&](std::size_t item, std::uint64_t&& value) {
                        ++delivered_again[item];
                        EXPECT_EQ(value, value_of(item));
                    },
                    options);
                if (rank == 0)
                    again = report;
            } catch (const std::exception& e) {
                errors[static_cast<std::size_t>(rank)] = e.what();
                if (rank == 0)
                    wake.raise();
            }
        });
        for (int rank = 0; rank < ranks; ++rank)
            ASSERT_EQ(errors[static_cast<std::size_t>(rank)], "") << where << " rank " << rank;
        EXPECT_TRUE(woke_in_time) << where << ": rank 0's run did not end without the stopped rank";
        for (std::size_t item = 0; item < kItems; ++item) {
            ASSERT_EQ(delivered[item], 1) << where << " item " << item;
            ASSERT_EQ(slots[item], value_of(item)) << where << " item " << item;
            ASSERT_EQ(delivered_again[item], 1) << where << " next run, item " << item;
        }
        EXPECT_EQ(first.left_behind, std::vector<int>{stopped}) << where;
        EXPECT_EQ(stopped_report.left_behind, std::vector<int>{stopped}) << where << ": it knows";
        std::size_t copies = 0;
        for (const auto& stats : first.ranks)
            copies += stats.reissued_items;
        EXPECT_GT(copies, 0U) << where << ": the stopped rank's items were handed out again";
        EXPECT_TRUE(again.left_behind.empty()) << where;
    }
}

INSTANTIATE_TEST_SUITE_P(Strategies, ReissueStrategy, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<Case>& param) {
                             std::string name = describe(param.param, 0);
                             for (char& ch : name)
                                 if (!std::isalnum(static_cast<unsigned char>(ch)))
                                     ch = '_';
                             return name + "_" + std::to_string(param.index);
                         });

// Without re-issue, rank 0 still gets every item once the stopped rank wakes: nothing is lost and
// nothing is computed twice.
TEST(ReissueTest, off_every_item_is_computed_once) {
    constexpr std::size_t kItems = 200;
    std::vector<std::atomic<int>> computed(kItems);
    std::vector<int> delivered(kItems, 0);
    wq::run_in_process(3, [&](wq::Transport& transport) {
        wq::Options options;
        options.reissue = false;
        options.strategy = "static_block";
        (void)wq::map_to(
            transport, kItems,
            [&](std::size_t item) {
                computed[item].fetch_add(1);
                return value_of(item);
            },
            [&](std::size_t item, std::uint64_t&&) { ++delivered[item]; }, options);
    });
    for (std::size_t item = 0; item < kItems; ++item) {
        EXPECT_EQ(computed[item].load(), 1) << item;
        EXPECT_EQ(delivered[item], 1) << item;
    }
}

// wq::wait_for_left_behind: rank 0 hears the stopped rank leave once it wakes, and names it while it
// has not.
TEST(ReissueTest, wait_for_left_behind_names_a_rank_until_it_wakes) {
    Flag wake;
    std::vector<int> before, after;
    wq::run_in_process(2, [&](wq::Transport& transport) {
        wq::Options options;
        options.strategy = "static_block";
        options.silent_rank_s = 0.1;
        std::atomic<bool> once{false};
        const wq::RunReport report = wq::map_to(
            transport, 40,
            [&](std::size_t item) {
                if (transport.rank() == 1 && !once.exchange(true))
                    (void)wake.wait_for(60s);
                return value_of(item);
            },
            [](std::size_t, std::uint64_t&&) {}, options);
        if (transport.rank() == 0) {
            before = wq::wait_for_left_behind(transport, report, 0.05s);
            wake.raise();
            after = wq::wait_for_left_behind(transport, report, 30s);
        }
    });
    EXPECT_EQ(before, std::vector<int>{1});
    EXPECT_TRUE(after.empty());
}

// Bad values of the silence bound are a ConfigError on every rank, before any work.
TEST(ReissueTest, a_silence_bound_of_zero_is_refused_on_every_rank) {
    std::atomic<int> refused{0};
    wq::run_in_process(3, [&](wq::Transport& transport) {
        wq::Options options;
        options.silent_rank_s = 0.0;
        try {
            (void)wq::map(
                transport, 10, [](std::size_t item) { return item; }, options);
        } catch (const wq::ConfigError& e) {
            if (std::string(e.what()).find("silent-rank bound") != std::string::npos)
                ++refused;
        }
    });
    EXPECT_EQ(refused.load(), 3);
}

// Ranks that disagree on re-issue are told so before any work.
TEST(ReissueTest, ranks_that_disagree_on_reissue_get_a_config_error) {
    std::atomic<int> refused{0};
    wq::run_in_process(2, [&](wq::Transport& transport) {
        wq::Options options;
        options.reissue = transport.rank() == 0;
        try {
            (void)wq::map(
                transport, 10, [](std::size_t item) { return item; }, options);
        } catch (const wq::ConfigError& e) {
            if (std::string(e.what()).find("reissue") != std::string::npos)
                ++refused;
        }
    });
    EXPECT_EQ(refused.load(), 2);
}

}  // namespace

namespace {

// Results of unequal sizes (vectors: "raw vectors"), which rank 0 cuts apart by their lengths when a
// piece overlaps a delivered copy: every item still arrives once, whole, at 2-4 ranks, for every
// static grain, master_worker and work_stealing.
TEST(ReissueTest, pieces_of_vectors_are_cut_apart_and_leave_no_item_behind) {
    for (int round = 0; round < 60; ++round) {
        for (const char* strategy : {"static_block", "master_worker", "work_stealing"}) {
            const int ranks = 2 + round % 3;
            const std::size_t items = static_cast<std::size_t>(1 + (round * 7) % 40);
            std::vector<int> delivered(items, 0);
            std::atomic<bool> ok{true};
            wq::run_in_process(ranks, [&](wq::Transport& transport) {
                wq::Options options;
                options.strategy = strategy;
                options.grain = static_cast<std::size_t>(1 + round % 8);
                (void)wq::map_to(
                    transport, items,
                    [&](wq::Range range) {
                        std::this_thread::sleep_for(std::chrono::microseconds(100 * (1 + transport.rank())));
                        std::vector<std::vector<double>> out;
                        for (std::size_t item = range.first; item < range.end(); ++item)
                            out.emplace_back(3, static_cast<double>(item));
                        return out;
                    },
                    [&](std::size_t item, std::vector<double>&& row) {
                        ++delivered[item];
                        if (row.size() != 3 || row[0] != static_cast<double>(item))
                            ok = false;
                    },
                    options);
            });
            const std::string where = std::string(strategy) + " P=" + std::to_string(ranks) +
                                      " N=" + std::to_string(items) + " round " + std::to_string(round);
            EXPECT_TRUE(ok) << where;
            for (std::size_t item = 0; item < items; ++item)
                ASSERT_EQ(delivered[item], 1) << where << " item " << item;
        }
    }
}

}  // namespace
