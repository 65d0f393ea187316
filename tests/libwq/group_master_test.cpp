// master_worker with groups (Options::group_size) on the in-process transport: every item is
// computed once and reaches rank 0 at its index for every chunk policy at 1..8 ranks and group
// sizes 1-4 (groups larger than the ranks, groups that do not divide them), with random delays, a
// slow group, each coordinator placement, retries and a resumed journal; rank 0 answers one request
// per batch, not per chunk; and bad group sizes are refused on every rank.

#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <wq/testing.hpp>
#include <wq/wq.hpp>

namespace {

std::uint64_t value_of(std::size_t item) { return item * 2654435761ULL; }

// A run's parameters, printed with any failure so that it can be replayed.
struct GroupRun {
    std::string chunk = "fac2";
    int ranks = 1;
    int group_size = 2;
    std::size_t items = 97;
    wq::CoordinatorMode mode = wq::CoordinatorMode::thread;
    bool threads = true;   // the in-process transport's thread support
    double delay_s = 0.0;  // random per-item delays up to this
    std::uint64_t seed = 0;
    std::string slowdown;  // parse_slowdown's "R=F,..."
    bool range_body = false;
    double item_s = 0.0;  // each item's body sleeps this long (what slowdown multiplies)

    [[nodiscard]] std::string describe() const {
        return chunk + " P=" + std::to_string(ranks) + " G=" + std::to_string(group_size) +
               " N=" + std::to_string(items) + " coordinator " +
               std::string(wq::coordinator_mode_name(mode)) + (threads ? "" : " (one thread)") +
               (delay_s > 0 ? " delays " + std::to_string(delay_s) + " s seed " + std::to_string(seed) : "") +
               (slowdown.empty() ? "" : " slowdown " + slowdown) + (range_body ? " range body" : "");
    }
};

void sleep_item(double seconds) {
    if (seconds > 0.0)
        std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
}

// "wf" needs one weight per worker: 1, 2, 3, 1, 2, 3...
std::string policy_for(const std::string& chunk, int workers) {
    if (chunk != "wf")
        return chunk;
    std::string spec = "wf:";
    for (int w = 0; w < workers; ++w)
        spec += (w > 0 ? "," : "") + std::to_string(1 + w % 3);
    return spec;
}

// Runs the setup and checks that every item was delivered once to its slot and counted once. With
// Options::reissue (on, the default) an item may be computed twice, the second copy dropped.
void check_exactly_once(const GroupRun& s) {
    if (s.mode == wq::CoordinatorMode::dedicated && s.ranks < 2)
        return;
    const std::string where = s.describe();
    std::vector<std::atomic<int>> computed(s.items);
    std::vector<std::uint64_t> results;
    wq::RunReport report;
    wq::run_in_process(
        s.ranks,
        [&](wq::Transport& transport) {
            wq::Options options;
            options.strategy = wq::StrategyKind::master_worker;
            const int workers = s.mode == wq::CoordinatorMode::dedicated ? s.ranks - 1 : s.ranks;
            options.chunk = policy_for(s.chunk, workers);
            options.group_size = s.group_size;
            options.coordinator = s.mode;
            wq::testing::Heterogeneity heterogeneity;
            heterogeneity.random_delay_s = s.delay_s;
            heterogeneity.delay_seed = s.seed;
            if (!s.slowdown.empty())
                heterogeneity.slowdown = wq::testing::parse_slowdown(s.slowdown, s.ranks);
            wq::RunReport local;
            std::vector<std::uint64_t> values;
            if (s.range_body) {
                values = wq::map(transport, s.items,
                                 wq::testing::with_heterogeneity(
                                     [&](wq::Range range) {
                                         std::vector<std::uint64_t> out;
                                         for (std::size_t item = range.first; item < range.end(); ++item) {
                                             sleep_item(s.item_s);
                                             computed[item].fetch_add(1);
                                             out.push_back(value_of(item));
                                         }
                                         return out;
                                     },
                                     heterogeneity, transport.rank()),
                                 options, &local);
            } else {
                values = wq::map(transport, s.items,
                                 wq::testing::with_heterogeneity(
                                     [&](std::size_t item) {
                                         sleep_item(s.item_s);
                                         computed[item].fetch_add(1);
                                         return value_of(item);
                                     },
                                     heterogeneity, transport.rank()),
                                 options, &local);
            }
            if (transport.rank() == 0) {
                results = std::move(values);
                report = std::move(local);
            }
        },
        s.threads);
    ASSERT_EQ(results.size(), s.items) << where;
    for (std::size_t item = 0; item < s.items; ++item) {
        ASSERT_GE(computed[item].load(), 1) << where << " item " << item;
        ASSERT_EQ(results[item], value_of(item)) << where << " item " << item;
    }
    std::size_t total = 0;
    for (const auto& rank : report.ranks)
        total += rank.items - rank.duplicate_items;
    EXPECT_EQ(total, s.items) << where;
    if (s.mode == wq::CoordinatorMode::dedicated) {
        EXPECT_EQ(report.ranks[0].items, 0U) << where << ": a dedicated coordinator computes nothing";
    }
}

class GroupMaster : public ::testing::TestWithParam<std::string> {};

TEST_P(GroupMaster, every_item_once_at_1_to_8_ranks_and_group_sizes_1_to_4) {
    for (int group_size : {1, 2, 3, 4}) {
        for (int ranks = 1; ranks <= 8; ++ranks) {
            for (std::size_t items :
                 {std::size_t{0}, std::size_t{1}, std::size_t(ranks + 1), std::size_t{97}}) {
                GroupRun s;
                s.chunk = GetParam();
                s.ranks = ranks;
                s.group_size = group_size;
                s.items = items;
                check_exactly_once(s);
            }
        }
    }
}

TEST_P(GroupMaster, every_item_once_with_random_delays_and_every_coordinator_placement) {
    const struct {
        wq::CoordinatorMode mode;
        bool threads;
    } placements[] = {{wq::CoordinatorMode::thread, true},
                      {wq::CoordinatorMode::automatic, false},  // inline: one thread only
                      {wq::CoordinatorMode::dedicated, true}};
    for (const auto& placement : placements) {
        for (int ranks : {2, 3, 5, 8}) {
            for (int group_size : {2, 3}) {
                GroupRun s;
                s.chunk = GetParam();
                s.ranks = ranks;
                s.group_size = group_size;
                s.items = 60;
                s.mode = placement.mode;
                s.threads = placement.threads;
                s.delay_s = 200e-6;
                s.seed = static_cast<std::uint64_t>(ranks * 10 + group_size);
                s.range_body = ranks % 2 == 1;
                check_exactly_once(s);
            }
        }
    }
}

TEST_P(GroupMaster, every_item_once_with_a_slow_group) {
    // Ranks 2 and 3 (the second group of two) eight times slower than the others.
    GroupRun s;
    s.chunk = GetParam();
    s.ranks = 6;
    s.group_size = 2;
    s.items = 80;
    s.item_s = 50e-6;
    s.delay_s = 50e-6;
    s.seed = 7;
    s.slowdown = "2=8,3=8";
    check_exactly_once(s);
}

INSTANTIATE_TEST_SUITE_P(EveryPolicy, GroupMaster,
                         ::testing::Values("ss", "fixed:3", "gss", "tss", "fac2", "wf", "awf-b", "awf-c",
                                           "af"),
                         [](const auto& param_info) {
                             std::string name = param_info.param;
                             for (char& ch : name) {
                                 if (std::isalnum(static_cast<unsigned char>(ch)) == 0)
                                     ch = '_';
                             }
                             return name;
                         });

// Runs follow each other on one transport, as over MPI: no message of a run is left for the next.
TEST(GroupMasterRuns, successive_runs_on_one_transport_each_compute_every_item_once) {
    for (int ranks : {2, 3, 4}) {
        wq::run_in_process(ranks, [&](wq::Transport& transport) {
            for (const char* chunk : {"ss", "fixed:4", "gss", "tss", "fac2", "awf-b", "awf-c", "af"}) {
                for (std::size_t items :
                     {std::size_t{0}, std::size_t{1}, std::size_t(ranks), std::size_t{101}}) {
                    wq::Options options;
                    options.chunk = chunk;
                    options.group_size = 2;
                    const auto values = wq::map(
                        transport, items, [](std::size_t item) { return value_of(item); }, options);
                    if (transport.rank() != 0)
                        continue;
                    ASSERT_EQ(values.size(), items) << chunk << " P=" << ranks << " N=" << items;
                    for (std::size_t item = 0; item < items; ++item)
                        ASSERT_EQ(values[item], value_of(item))
                            << chunk << " P=" << ranks << " item " << item;
                }
            }
        });
    }
}

// With "ss" every batch is one item per member, and the members' chunks one item each: rank 0's
// master hands out N / G batches for N chunks. Its assignments are the trace's events on the
// coordinator's thread.
TEST(GroupMasterTrace, rank_0_answers_one_request_per_batch) {
    constexpr std::size_t kItems = 400;
    wq::RunReport report;
    wq::run_in_process(8, [&](wq::Transport& transport) {
        wq::Options options;
        options.chunk = "ss";
        options.group_size = 4;
        options.trace = true;
        wq::RunReport local = wq::for_each(
            transport, kItems, [](std::size_t) {}, options);
        if (transport.rank() == 0)
            report = std::move(local);
    });
    std::size_t batches = 0;
    std::size_t chunks = 0;
    std::vector<int> covered(kItems, 0);
    for (const wq::TraceEvent& event : report.events) {
        if (event.kind == wq::TraceKind::assign && event.thread == wq::coordinator_thread) {
            ++batches;
            EXPECT_EQ(event.count, 4U) << "a batch of ss is one item per member";
            EXPECT_TRUE(event.to == 0 || event.to == 4)
                << "batches go to the leaders, not to rank " << event.to;
        }
        if (event.kind == wq::TraceKind::chunk) {
            ++chunks;
            for (std::size_t item = event.first; item < event.first + event.count; ++item)
                ++covered[item];
        }
    }
    EXPECT_EQ(batches, kItems / 4);
    EXPECT_EQ(chunks, kItems);
    for (std::size_t item = 0; item < kItems; ++item)
        ASSERT_EQ(covered[item], 1) << "item " << item;
    std::size_t reported_chunks = 0;
    for (const auto& rank : report.ranks)
        reported_chunks += rank.chunks;
    EXPECT_EQ(reported_chunks, kItems);
}

TEST(GroupMasterRetries, a_failing_first_call_is_retried_and_every_result_arrives) {
    constexpr std::size_t kItems = 120;
    for (int ranks : {1, 3, 4}) {
        std::mutex mutex;
        std::vector<int> first_call_on_rank(static_cast<std::size_t>(ranks), 1);
        std::vector<std::uint64_t> results;
        std::size_t retried = 0;
        wq::run_in_process(ranks, [&](wq::Transport& transport) {
            wq::Options options;
            options.chunk = "gss";
            options.group_size = 2;
            options.retries = 8;  // more than the ranks: a retry that meets a rank's first call fails again
            wq::RunReport local;
            auto values = wq::map(
                transport, kItems,
                [&](std::size_t item) {
                    {
                        // Every rank's first call fails once.
                        const std::lock_guard lock(mutex);
                        int& first = first_call_on_rank[static_cast<std::size_t>(transport.rank())];
                        if (first == 1) {
                            first = 0;
                            throw std::runtime_error("a flaky first call");
                        }
                    }
                    return value_of(item);
                },
                options, &local);
            if (transport.rank() == 0) {
                results = std::move(values);
                retried = local.retries.size();
            }
        });
        ASSERT_EQ(results.size(), kItems) << "P=" << ranks;
        for (std::size_t item = 0; item < kItems; ++item)
            ASSERT_EQ(results[item], value_of(item)) << "P=" << ranks << " item " << item;
        // Each rank fails once, on its first call, if it makes one.
        EXPECT_GE(retried, 1U) << "P=" << ranks;
        EXPECT_LE(retried, static_cast<std::size_t>(ranks)) << "P=" << ranks;
    }
}

// An error on a member whose go and bye come through its leader ends the run on every rank, with
// the error's rank and text, and leaves nothing behind for the next run on the same transports
// (rank 0's abort goes straight to the member, and may overtake its go or fall behind its bye).
TEST(GroupMasterErrors, an_error_on_a_relayed_member_ends_the_run_everywhere_and_the_next_run_is_whole) {
    int failed_runs = 0;
    for (const auto mode : {wq::CoordinatorMode::thread, wq::CoordinatorMode::dedicated}) {
        for (int round = 0; round < 12; ++round) {
            constexpr int kRanks = 7;
            constexpr std::size_t kItems = 300;
            std::mutex mutex;
            std::vector<std::string> errors(kRanks);
            std::atomic<bool> thrown{false};
            std::vector<std::uint64_t> second;
            // Thread mode: groups {0,1,2} {3,4,5} {6}; dedicated: {1,2,3} {4,5,6}. Ranks 4-6 are
            // members relayed by rank 3, or (dedicated) rank 4's group with rank 4 itself.
            const int failing = 4 + round % 3;
            wq::run_in_process(kRanks, [&](wq::Transport& transport) {
                wq::Options options;
                options.chunk = "ss";
                options.group_size = 3;
                options.coordinator = mode;
                try {
                    (void)wq::map(
                        transport, kItems,
                        [&](std::size_t item) {
                            if (transport.rank() == failing) {
                                thrown = true;
                                throw std::runtime_error("member failure");
                            }
                            std::this_thread::sleep_for(std::chrono::microseconds(50));
                            return value_of(item);
                        },
                        options);
                } catch (const wq::Error& e) {
                    const std::lock_guard lock(mutex);
                    errors[static_cast<std::size_t>(transport.rank())] = e.what();
                }
                auto values = wq::map(
                    transport, kItems, [](std::size_t item) { return value_of(item); }, options);
                if (transport.rank() == 0)
                    second = std::move(values);
            });
            // The failing rank may (rarely, on a loaded machine) have been given no item at all.
            if (thrown) {
                ++failed_runs;
                for (int rank = 0; rank < kRanks; ++rank) {
                    const std::string& error = errors[static_cast<std::size_t>(rank)];
                    EXPECT_NE(error.find("member failure"), std::string::npos)
                        << "rank " << rank << " round " << round << ": '" << error << "'";
                }
            }
            ASSERT_EQ(second.size(), kItems);
            for (std::size_t item = 0; item < kItems; ++item)
                ASSERT_EQ(second[item], value_of(item)) << "round " << round << " item " << item;
        }
    }
    EXPECT_GT(failed_runs, 0) << "no run met the failing rank";
}

TEST(GroupMasterJournal, a_run_aborted_by_a_body_resumes_with_groups) {
    constexpr std::size_t kItems = 600;
    const std::string path = ::testing::TempDir() + "group_master_journal.wqj";
    std::remove(path.c_str());
    const auto run = [&](int ranks, const wq::Options& options, bool plant_failure, std::size_t& computed,
                         std::vector<std::uint64_t>& results, wq::RunReport& report) {
        std::atomic<std::size_t> calls{0};
        int errors = 0;
        std::mutex mutex;
        wq::run_in_process(ranks, [&](wq::Transport& transport) {
            try {
                wq::RunReport local;
                auto values = wq::map(
                    transport, kItems,
                    [&](std::size_t item) {
                        if (plant_failure && item == 590)  // late in the last block: others are in
                            throw std::runtime_error("planted failure");
                        ++calls;
                        return value_of(item);
                    },
                    options, &local);
                if (transport.rank() == 0) {
                    results = std::move(values);
                    report = std::move(local);
                }
            } catch (const wq::Error&) {
                const std::lock_guard lock(mutex);
                ++errors;
            }
        });
        computed = calls.load();
        return errors;
    };
    wq::Options write;
    write.strategy = wq::StrategyKind::static_block;
    write.journal = path;
    write.max_message_bytes = 1024;
    std::size_t computed = 0;
    std::vector<std::uint64_t> results;
    wq::RunReport report;
    ASSERT_EQ(run(3, write, true, computed, results, report), 3) << "the first run fails on every rank";

    wq::Options resume;
    resume.chunk = "fac2";
    resume.group_size = 2;
    resume.journal = path;
    resume.resume = true;
    ASSERT_EQ(run(4, resume, false, computed, results, report), 0);
    ASSERT_EQ(results.size(), kItems);
    for (std::size_t item = 0; item < kItems; ++item)
        ASSERT_EQ(results[item], value_of(item)) << "item " << item;
    EXPECT_GT(report.replayed_items, 0U);
    std::size_t copies = 0;  // Options::reissue: items computed twice, dropped once
    for (const auto& rank : report.ranks)
        copies += rank.duplicate_items;
    EXPECT_EQ(computed - copies + report.replayed_items, kItems) << "only the missing items, once each";
    std::remove(path.c_str());
}

// Runs a for_each at `ranks` ranks with `group_size(rank)` and `strategy`; returns each rank's
// ConfigError text ("" if none).
template <class GroupSize>
std::vector<std::string> config_errors(int ranks, GroupSize&& group_size,
                                       const char* strategy = "master_worker") {
    std::vector<std::string> messages(static_cast<std::size_t>(ranks));
    wq::run_in_process(ranks, [&](wq::Transport& transport) {
        wq::Options options;
        options.strategy = strategy;
        options.group_size = group_size(transport.rank());
        try {
            wq::for_each(
                transport, 10, [](std::size_t) {}, options);
        } catch (const wq::ConfigError& e) {
            messages[static_cast<std::size_t>(transport.rank())] = e.what();
        }
    });
    return messages;
}

TEST(GroupMasterOptions, bad_group_sizes_are_refused_on_every_rank) {
    for (const auto& message : config_errors(3, [](int) { return -2; }))
        EXPECT_NE(message.find("group size must be at least 0"), std::string::npos) << message;
    for (const auto& message : config_errors(
             3, [](int) { return 2; }, "work_stealing"))
        EXPECT_NE(message.find("needs strategy master_worker"), std::string::npos) << message;
    for (const auto& message : config_errors(3, [](int rank) { return rank == 1 ? 3 : 2; }))
        EXPECT_NE(message.find("group size '2' but rank 1 has '3'"), std::string::npos) << message;
    // Ranks that disagree on who leads whom (relays, core/relay.hpp): rank 3 takes itself for the
    // leader of ranks 3-5, while rank 2 expects rank 3's hello and rank 4 leads rank 5. Every hello
    // still reaches rank 0, which tells every rank; none waits for a hello that went elsewhere.
    for (const int odd : {3, 4}) {
        for (const auto& message : config_errors(6, [&](int rank) { return rank == odd ? 3 : 2; }))
            EXPECT_NE(message.find("group size '2' but rank " + std::to_string(odd) + " has '3'"),
                      std::string::npos)
                << message;
    }
    for (const auto& message : config_errors(
             3, [](int) { return 1; }, "work_stealing"))
        EXPECT_TRUE(message.empty()) << "1 is a single master, which every strategy accepts: " << message;
}

}  // namespace
