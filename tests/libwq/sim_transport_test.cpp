// libwq over SimGrid (wq::SimTransport, wq::sim::run): every strategy and several chunk policies
// deliver every item exactly once at 1 to 64 simulated ranks; simulated time replaces real time; a
// simple case's makespan matches the hand-computed one; slow hosts hurt static_block more than
// master_worker; errors and a run that never ends come back as exceptions.

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <wq/detail/clock.hpp>
#include <wq/sim_transport.hpp>
#include <wq/wq.hpp>

#include "sim_test_settings.hpp"

namespace {

constexpr double kItemS = 1e-3;  // the cost of one item at nominal speed

std::uint64_t value_of(std::size_t item) { return item * 2654435761ULL + 7; }

using wq::test::run_sim;  // with the settings of WQ_SIM_TEST_CFG (sim_test_settings.hpp)

// A dead rank's actor stays suspended to the end, and with actors on threads (the sanitizer builds)
// SimGrid 3.32 never ends that thread: the engine's destructor waits for it (a rank killed there
// unwinds through the body's catch and blocks in its next send, tried). The plain build runs these.
bool actors_on_threads() {
    const std::vector<std::string> settings = wq::test::sim_test_settings();
    return std::find(settings.begin(), settings.end(), "contexts/factory:thread") != settings.end();
}

struct Outcome {
    wq::sim::Result sim;
    std::uint64_t messages = 0;  // sent over all ranks, as SimTransport counted them
};

// Runs a map of `items` items, each costing kItemS, at `ranks` simulated ranks with `options`, and
// checks on rank 0 that every item was computed once and its result is in its slot.
Outcome map_and_check(int ranks, std::size_t items, const wq::Options& options,
                      const wq::sim::Config& config = {}) {
    std::vector<std::atomic<int>> calls(items);
    std::vector<std::uint64_t> results;
    Outcome outcome;
    outcome.sim = run_sim(config, ranks, [&](wq::Transport& transport, int rank) {
        auto got = wq::map(
            transport, items,
            [&](std::size_t item) {
                calls[item].fetch_add(1);
                wq::sim::compute(kItemS);
                return value_of(item);
            },
            options);
        if (rank == 0)
            results = std::move(got);
    });
    const std::string where = "strategy " + std::string(options.strategy.name()) + ", chunk " +
                              options.chunk.name() + ", " + std::to_string(ranks) + " ranks, " +
                              std::to_string(items) + " items";
    EXPECT_EQ(results.size(), items) << where;
    for (std::size_t item = 0; item < items; ++item) {
        if (options.reissue)  // a copy may compute an item twice; it is delivered once
            EXPECT_GE(calls[item].load(), 1) << where << ": item " << item;
        else
            EXPECT_EQ(calls[item].load(), 1) << where << ": item " << item;
        if (item < results.size()) {
            EXPECT_EQ(results[item], value_of(item)) << where << ": item " << item;
        }
    }
    for (const auto& rank : outcome.sim.ranks)
        outcome.messages += rank.messages_sent;
    EXPECT_GT(outcome.sim.makespan_s, 0.0) << where;
    return outcome;
}

// Re-issue off: these tests compare simulated runs with hand-computed makespans and count each item's
// calls; copies of outstanding work (Options::reissue) would add calls and shorten some tails.
wq::Options options_of(const std::string& strategy, const std::string& chunk = "fac2") {
    wq::Options options;
    options.reissue = false;
    options.strategy = strategy;
    options.chunk = chunk;
    return options;
}

class SimEveryStrategy : public ::testing::TestWithParam<std::string> {};

TEST_P(SimEveryStrategy, delivers_every_item_once_at_1_2_3_8_and_64_ranks) {
    for (const int ranks : {1, 2, 3, 8, 64})
        map_and_check(ranks, 300, options_of(GetParam()));
}

INSTANTIATE_TEST_SUITE_P(SimTransport, SimEveryStrategy, ::testing::ValuesIn(wq::strategy_names()));

TEST(SimTransport, master_worker_chunk_policies_deliver_every_item_once) {
    for (const char* chunk : {"ss", "fixed:3", "gss", "tss", "awf-b", "awf-c", "af", "wf:1,2,1"})
        map_and_check(3, 200, options_of("master_worker", chunk));
}

// Groups (Options::group_size) take the answers to requests off rank 0: at 64 ranks with ss, rank 0
// sends one batch per request of 8 leaders instead of one chunk per request of everybody; and the
// leaders relay their members' hellos, results and dones in bundles (core/relay.hpp), so that a
// rank 0 that only coordinates also receives fewer messages (one that computes still serves its
// own group's requests and takes its results one by one). Every item still arrives once in its slot.
TEST(SimTransport, master_worker_in_groups_delivers_every_item_once_and_unloads_rank_0) {
    const std::size_t items = 2000;
    const auto rank_0 = [&](int group_size, wq::CoordinatorMode mode) {
        auto options = options_of("master_worker", "ss");
        options.group_size = group_size;
        options.coordinator = mode;
        return map_and_check(64, items, options).sim.ranks.at(0);
    };
    const auto flat = rank_0(0, wq::CoordinatorMode::automatic);
    const auto grouped = rank_0(8, wq::CoordinatorMode::automatic);
    EXPECT_LT(grouped.messages_sent, flat.messages_sent / 2)
        << "rank 0 sent " << grouped.messages_sent << " messages in groups of 8, " << flat.messages_sent
        << " with one master";
    const auto flat_dedicated = rank_0(0, wq::CoordinatorMode::dedicated);
    const auto grouped_dedicated = rank_0(8, wq::CoordinatorMode::dedicated);
    EXPECT_LT(grouped_dedicated.messages_received, flat_dedicated.messages_received / 2)
        << "a dedicated rank 0 received " << grouped_dedicated.messages_received
        << " messages in groups of 8, " << flat_dedicated.messages_received << " with one master";
    for (const int group_size : {2, 3, 5})
        for (const int ranks : {1, 2, 7, 16}) {
            auto options = options_of("master_worker", "fac2");
            options.group_size = group_size;
            map_and_check(ranks, 500, options);
        }
}

// With relays, what rank 0 handles no longer grows with the ranks: at 512 ranks in groups of 64,
// one item each, a dedicated rank 0 receives fewer messages than there are ranks (without groups:
// a hello, a result and a done from every rank).
TEST(SimTransport, in_groups_rank_0_receives_fewer_messages_than_there_are_ranks) {
    constexpr int kRanks = 512;
    auto options = options_of("master_worker", "fac2");
    options.coordinator = wq::CoordinatorMode::dedicated;
    options.group_size = 64;
    const auto grouped = map_and_check(kRanks, kRanks, options).sim.ranks.at(0);
    EXPECT_LT(grouped.messages_received, static_cast<std::uint64_t>(kRanks));
    options.group_size = 0;
    const auto flat = map_and_check(kRanks, kRanks, options).sim.ranks.at(0);
    EXPECT_GE(flat.messages_received, static_cast<std::uint64_t>(3 * (kRanks - 1)));
}

TEST(SimTransport, a_dedicated_coordinator_delivers_every_item_once) {
    for (const auto& strategy : wq::strategy_names()) {
        wq::Options options = options_of(strategy);
        options.coordinator = wq::CoordinatorMode::dedicated;
        map_and_check(4, 150, options);
    }
}

TEST(SimTransport, runs_the_coordinator_inline_and_on_simulated_time) {
    wq::RunReport report;
    const wq::sim::Result sim = run_sim({}, 2, [&](wq::Transport& transport, int rank) {
        EXPECT_FALSE(transport.supports_threads());
        const double before_s = wq::sim::now_s();
        const auto before = wq::detail::Clock::now();
        wq::detail::Clock::sleep_for(std::chrono::milliseconds(250));
        // The clock is SimGrid's: a quarter of a simulated second passed (plus the sleep's overshoot),
        // in no real time to speak of.
        const double slept_s = wq::detail::seconds_since(before);
        EXPECT_NEAR(slept_s, 0.25 + wq::sim::Config{}.wait.sleep_overshoot_s, 1e-9);
        EXPECT_NEAR(wq::sim::now_s() - before_s, slept_s, 1e-9);
        wq::RunReport mine;
        (void)wq::map(
            transport, 100,
            [](std::size_t item) {
                wq::sim::compute(kItemS);
                return item;
            },
            options_of("static_block"), &mine);
        if (rank == 0)
            report = mine;
    });
    EXPECT_EQ(report.coordinator, wq::CoordinatorMode::inline_);
    ASSERT_EQ(report.ranks.size(), 2U);
    // Each rank computed 50 items of 1 ms in simulated time: that is what libwq measured, too, plus
    // the sends of their 50 result pieces within the chunk (1 us each and their bytes at 0.1 ns).
    EXPECT_GE(report.ranks[1].busy_s, 50 * kItemS);
    EXPECT_LE(report.ranks[1].busy_s, 50 * kItemS + 50 * 2e-6);
    EXPECT_GE(sim.makespan_s, 0.25 + 50 * kItemS);
    // Real time is back once the simulation has ended.
    const auto a = wq::detail::Clock::now();
    EXPECT_EQ(wq::detail::clock_source_override.load(), nullptr);
    EXPECT_GE(wq::detail::Clock::now(), a);
}

TEST(SimTransport, two_runs_give_the_same_makespan_and_messages) {
    wq::sim::Config config;
    config.speed_spread = 0.3;
    const Outcome first = map_and_check(8, 400, options_of("work_stealing"), config);
    const Outcome second = map_and_check(8, 400, options_of("work_stealing"), config);
    EXPECT_EQ(first.messages, second.messages);
    // SimGrid's clock goes on from the first run's end, so the second's times differ in their last
    // bits at most (the CLI test wq_simulate.deterministic compares two processes' outputs exactly).
    EXPECT_NEAR(first.sim.makespan_s, second.sim.makespan_s, 1e-9 * first.sim.makespan_s);
}

TEST(SimTransport, static_block_makespan_matches_the_hand_computed_one) {
    // 800 items of 1 ms on 8 identical ranks: each rank computes its 100 items, 100 ms. On top: the
    // handshake (hello and go: two one-way latencies of 10 us, and the workers' back-off of at most
    // 200 us + 50 us overshoot before they see go), rank 0's handling of the 700 result messages of
    // the other ranks between its own items (1 us + 8 B x 0.1 ns... per message: under 1 ms in all),
    // and the end (done, bye: two latencies and at most one back-off sleep, 250 us). So the makespan
    // is 100 ms plus 0.7 ms to at most 2 ms.
    constexpr int kRanks = 8;
    constexpr std::size_t kItems = 800;
    const Outcome outcome = map_and_check(kRanks, kItems, options_of("static_block"));
    const double compute_s = static_cast<double>(kItems) / kRanks * kItemS;
    const double handling_s =
        static_cast<double>(kItems - kItems / kRanks) * wq::sim::MessageCost{}.receive_s;
    EXPECT_GE(outcome.sim.makespan_s, compute_s + handling_s);
    EXPECT_LE(outcome.sim.makespan_s, compute_s + 2e-3);
    for (const auto& rank : outcome.sim.ranks)
        EXPECT_NEAR(rank.compute_s, compute_s, 1e-9) << "rank " << rank.rank;
}

TEST(SimTransport, slow_hosts_make_static_block_slower_than_master_worker) {
    wq::sim::Config config;
    config.speed_spread = 0.6;  // hosts from 0.4 to 1.6 times the nominal speed
    const double static_s = map_and_check(8, 800, options_of("static_block"), config).sim.makespan_s;
    const double dynamic_s =
        map_and_check(8, 800, options_of("master_worker", "fac2"), config).sim.makespan_s;
    // static_block waits for its slowest host; master_worker gives the fast ones more.
    EXPECT_GT(static_s, 1.2 * dynamic_s)
        << "static_block " << static_s << " s, master_worker " << dynamic_s << " s";
}

TEST(SimTransport, runs_on_the_hosts_of_a_platform_file_in_their_order) {
    // Two hosts, the second twice as fast; a third rank shares the first host.
    const std::string path = ::testing::TempDir() + "wq_sim_platform.xml";
    {
        std::ofstream file(path);
        file << R"(<?xml version='1.0'?>
<!DOCTYPE platform SYSTEM "https://simgrid.org/simgrid.dtd">
<platform version="4.1">
  <zone id="two" routing="Full">
    <host id="slow" speed="1Gf"/>
    <host id="fast" speed="2Gf"/>
    <link id="wire" bandwidth="1GBps" latency="10us"/>
    <route src="slow" dst="fast"><link_ctn id="wire"/></route>
  </zone>
</platform>
)";
    }
    wq::sim::Config config;
    config.platform_file = path;
    if (::testing::UnitTest::GetInstance()->test_to_run_count() > 1)
        GTEST_SKIP()
            << "only the first simulation of a process can load a platform file (ctest runs each test alone)";
    const Outcome outcome = map_and_check(3, 300, options_of("static_block"), config);
    ASSERT_EQ(outcome.sim.ranks.size(), 3U);
    EXPECT_EQ(outcome.sim.ranks[0].host, "slow");
    EXPECT_EQ(outcome.sim.ranks[1].host, "fast");
    EXPECT_EQ(outcome.sim.ranks[2].host, "slow");
    // 100 items of 1 ms at nominal speed (1 Gf): 50 ms on the fast host; the slow host's two ranks
    // share its core, each 100 ms of computing stretched over about twice that.
    EXPECT_NEAR(outcome.sim.ranks[1].compute_s, 0.05, 1e-9);
    EXPECT_GT(outcome.sim.ranks[0].compute_s, 0.19);
}

TEST(SimTransport, one_senders_messages_arrive_in_order_whatever_their_sizes) {
    // Ranks 1 and 2 each send 40 messages to rank 0, large and small in turn (a small one would
    // overtake a large one on the wire); rank 0 must see each sender's in the order sent.
    constexpr int kMessages = 40;
    std::vector<std::vector<std::uint8_t>> seen(3);
    (void)run_sim({}, 3, [&](wq::Transport& transport, int rank) {
        if (rank != 0) {
            for (int k = 0; k < kMessages; ++k) {
                wq::Bytes payload(k % 2 == 0 ? 200000 : 8);
                payload[0] = static_cast<std::byte>(k);
                transport.send(0, wq::Mailbox::worker, 7, std::move(payload));
            }
            return;
        }
        for (int k = 0; k < 2 * kMessages; ++k) {
            const wq::Message message = transport.receive(wq::Mailbox::worker);
            seen[static_cast<std::size_t>(message.source)].push_back(
                static_cast<std::uint8_t>(message.payload[0]));
        }
        EXPECT_FALSE(transport.try_receive(wq::Mailbox::worker).has_value());
    });
    for (const int sender : {1, 2}) {
        ASSERT_EQ(seen[static_cast<std::size_t>(sender)].size(), static_cast<std::size_t>(kMessages));
        for (int k = 0; k < kMessages; ++k)
            EXPECT_EQ(seen[static_cast<std::size_t>(sender)][static_cast<std::size_t>(k)], k)
                << "sender " << sender;
    }
}

TEST(SimTransport, counts_messages_and_bytes_on_both_sides) {
    const Outcome outcome = map_and_check(3, 90, options_of("static_cyclic"));
    std::uint64_t sent = 0;
    std::uint64_t received = 0;
    std::uint64_t bytes_sent = 0;
    std::uint64_t bytes_received = 0;
    for (const auto& rank : outcome.sim.ranks) {
        sent += rank.messages_sent;
        received += rank.messages_received;
        bytes_sent += rank.bytes_sent;
        bytes_received += rank.bytes_received;
    }
    EXPECT_EQ(sent, received);
    EXPECT_EQ(bytes_sent, bytes_received);
    EXPECT_GE(sent, 90U);  // at least one result message per item from static_cyclic
}

TEST(SimTransport, a_body_that_throws_fails_the_run_on_rank_0) {
    EXPECT_THROW(run_sim({}, 3,
                         [](wq::Transport& transport, int) {
                             (void)wq::map(transport, 30, [](std::size_t item) {
                                 if (item == 17)
                                     throw std::runtime_error("item 17 failed");
                                 wq::sim::compute(kItemS);
                                 return item;
                             });
                         }),
                 wq::RemoteError);
}

TEST(SimTransport, a_run_that_never_ends_stops_at_the_time_limit) {
    wq::sim::Config config;
    config.time_limit_s = 5.0;
    EXPECT_THROW(run_sim(config, 2,
                         [](wq::Transport& transport, int) {
                             (void)transport.receive(wq::Mailbox::worker);  // nobody sends anything
                         }),
                 wq::sim::SimulationError);
}

TEST(SimTransport, rejects_an_invalid_configuration) {
    wq::sim::Config config;
    config.speed_spread = 1.0;
    EXPECT_THROW(run_sim(config, 2, [](wq::Transport&, int) {}), wq::ConfigError);
    EXPECT_THROW(run_sim({}, 0, [](wq::Transport&, int) {}), wq::ConfigError);
    EXPECT_THROW(wq::sim::compute(1.0), wq::Error);  // outside a simulation
}

// Config::stalls and Config::slowdowns: a stalled or dead rank over re-issue (Options::reissue).
struct StalledRun {
    wq::sim::Result sim;
    wq::RunReport report;  // rank 0's
};

// A map of `items` items at `ranks` ranks whose results rank 0 checks: each delivered once, in its
// slot, with its own value (an item may be computed twice under re-issue; only one copy is delivered).
StalledRun map_with_stalls(int ranks, std::size_t items, const wq::Options& options,
                           const wq::sim::Config& config) {
    std::vector<int> delivered(items, 0);
    std::vector<std::uint64_t> results(items, 0);
    StalledRun run;
    run.sim = run_sim(config, ranks, [&](wq::Transport& transport, int rank) {
        wq::RunReport report = wq::map_to(
            transport, items,
            [](std::size_t item) {
                wq::sim::compute(kItemS);
                return value_of(item);
            },
            [&](std::size_t item, std::uint64_t&& value) {
                delivered[item] += 1;
                results[item] = value;
            },
            options);
        if (rank == 0)
            run.report = std::move(report);
    });
    const std::string where =
        "strategy " + std::string(options.strategy.name()) + ", chunk " + options.chunk.name();
    for (std::size_t item = 0; item < items; ++item) {
        EXPECT_EQ(delivered[item], 1) << where << ": item " << item;
        EXPECT_EQ(results[item], value_of(item)) << where << ": item " << item;
    }
    return run;
}

std::vector<wq::Options> dynamic_strategies() {
    std::vector<wq::Options> all;
    for (const char* chunk : {"ss", "awf-c", "fac2"}) {
        wq::Options options;
        options.strategy = wq::StrategyKind::master_worker;
        options.chunk = chunk;
        all.push_back(options);
    }
    for (const wq::StrategyKind kind : {wq::StrategyKind::work_stealing, wq::StrategyKind::adaptive}) {
        wq::Options options;
        options.strategy = kind;
        all.push_back(options);
    }
    for (wq::Options& options : all)
        options.silent_rank_s = 0.05;  // simulated: keeps the dead rank's runs short
    return all;
}

TEST(SimStalls, a_stalled_rank_delays_nothing_but_its_own_items_with_reissue) {
    wq::sim::Config config;
    // Rank 2 stops at 10 ms for 30 ms, and goes on before the end of the run.
    config.stalls = {{2, 0.01, 0.03}};
    for (const wq::Options& options : dynamic_strategies()) {
        const StalledRun run = map_with_stalls(4, 240, options, config);
        const std::string where = std::string(options.strategy.name()) + " " + options.chunk.name();
        EXPECT_FALSE(run.sim.ranks[2].dead) << where;
        EXPECT_NEAR(run.sim.ranks[2].stalled_s, 0.03, 1e-12) << where;
        // 240 ms of work at 4 ranks less 30 ms of one: 67.5 ms at best; without re-issue rank 2's
        // items held at 10 ms would wait for 40 ms + the rest. Within 10 % of the best.
        EXPECT_LT(run.sim.ranks[0].end_s, 0.0675 * 1.1) << where;
    }
}

// A stall that outlasts the run's results: rank 0 ends without the rank, which goes on later, finds
// what was sent to it meanwhile (the run's end among it) and returns. (It never returned while
// SimGrid kept the transfers that began during its stall suspended: the run then hit its limit.)
TEST(SimStalls, a_rank_whose_stall_outlasts_the_results_is_left_behind_and_returns_when_it_goes_on) {
    wq::sim::Config config;
    config.stalls = {{2, 0.01, 0.2}};
    config.time_limit_s = 2.0;
    for (const wq::Options& options : dynamic_strategies()) {
        const StalledRun run = map_with_stalls(4, 240, options, config);
        const std::string where = std::string(options.strategy.name()) + " " + options.chunk.name();
        EXPECT_FALSE(run.sim.ranks[2].dead) << where;
        EXPECT_EQ(run.report.left_behind, std::vector<int>{2}) << where;
        EXPECT_LT(run.sim.ranks[0].end_s, 0.2) << where << ": rank 0 waited for the stalled rank";
        EXPECT_GE(run.sim.ranks[2].end_s, 0.21) << where << ": it returned only after its stall";
    }
}

// A finite stall at 16 ranks, with adaptive's releases and with master_worker in groups under a
// dedicated coordinator: every run ends, every item once (both never ended before the fix above).
TEST(SimStalls, adaptive_and_groups_end_after_a_finite_stall_at_16_ranks) {
    wq::sim::Config config;
    config.stalls = {{5, 0.05, 0.05}};
    config.time_limit_s = 5.0;
    std::vector<wq::Options> cases(3);
    cases[0].strategy = wq::StrategyKind::adaptive;
    cases[1].strategy = wq::StrategyKind::adaptive;
    cases[1].reissue = false;
    cases[2].strategy = wq::StrategyKind::master_worker;
    cases[2].chunk = "af";
    cases[2].group_size = 4;
    cases[2].coordinator = wq::CoordinatorMode::dedicated;
    for (const wq::Options& options : cases) {
        const StalledRun run = map_with_stalls(16, 1600, options, config);
        EXPECT_NEAR(run.sim.ranks[5].stalled_s, 0.05, 1e-12) << options.strategy.name();
        EXPECT_TRUE(run.report.left_behind.empty()) << options.strategy.name();
    }
}

TEST(SimStalls, a_dead_rank_is_left_behind_and_every_item_delivered_once_with_reissue) {
    if (actors_on_threads())
        GTEST_SKIP() << "a dead rank's actor cannot end on a thread of its own (SimGrid 3.32)";
    wq::sim::Config config;
    config.stalls = {{3, 0.02, std::numeric_limits<double>::infinity()}};
    for (const wq::Options& options : dynamic_strategies()) {
        const StalledRun run = map_with_stalls(4, 240, options, config);
        const std::string where = std::string(options.strategy.name()) + " " + options.chunk.name();
        EXPECT_TRUE(run.sim.ranks[3].dead) << where;
        EXPECT_NEAR(run.sim.ranks[3].end_s, 0.02, 1e-12) << where;
        EXPECT_EQ(run.report.left_behind, std::vector<int>{3}) << where;
        std::size_t reissued = 0;
        for (const wq::RankStats& stats : run.report.ranks)
            reissued += stats.reissued_items;
        EXPECT_GT(reissued, 0U) << where;  // the dead rank's items came from copies
    }
}

TEST(SimStalls, without_reissue_a_dead_ranks_items_never_arrive_and_the_time_limit_ends_the_run) {
    if (actors_on_threads())
        GTEST_SKIP() << "a dead rank's actor cannot end on a thread of its own (SimGrid 3.32)";
    wq::sim::Config config;
    config.stalls = {{1, 0.005, std::numeric_limits<double>::infinity()}};
    config.time_limit_s = 1.0;  // bounds the run that cannot end
    wq::Options options;
    options.strategy = wq::StrategyKind::master_worker;
    options.chunk = "fac2";
    options.reissue = false;
    try {
        (void)run_sim(config, 3, [&](wq::Transport& transport, int) {
            (void)wq::map(
                transport, 120,
                [](std::size_t item) {
                    wq::sim::compute(kItemS);
                    return item;
                },
                options);
        });
        ADD_FAILURE() << "the run ended without the dead rank's items";
    } catch (const wq::sim::SimulationError& e) {
        EXPECT_NE(std::string(e.what()).find("1 (dead)"), std::string::npos) << e.what();
    }
}

TEST(SimStalls, a_stall_passes_no_compute_time_and_delays_a_static_rank_by_its_length) {
    wq::sim::Config config;
    config.stalls = {{1, 0.0025, 0.1}};  // in the middle of rank 1's third item
    wq::Options options;
    options.strategy = wq::StrategyKind::static_block;
    options.reissue = false;
    const StalledRun run = map_with_stalls(2, 20, options, config);
    const wq::sim::RankResult& stalled = run.sim.ranks[1];
    EXPECT_NEAR(stalled.stalled_s, 0.1, 1e-12);
    EXPECT_NEAR(stalled.compute_s, 10 * kItemS, 1e-9);  // ten items of 1 ms, the stall not counted
    EXPECT_GT(stalled.end_s, 0.1 + 10 * kItemS);
    EXPECT_LT(stalled.end_s, 0.1 + 10 * kItemS + 0.005);  // + messages, well under one item more
    EXPECT_LT(run.sim.ranks[0].compute_s, 10 * kItemS + 1e-9);
}

TEST(SimStalls, a_slow_ranks_items_cost_its_factor_more) {
    wq::sim::Config config;
    config.slowdowns = {{1, 3.0}};
    wq::Options options;
    options.strategy = wq::StrategyKind::static_block;
    options.reissue = false;  // with it, rank 0 would take copies of the slow rank's items
    const StalledRun run = map_with_stalls(2, 20, options, config);
    EXPECT_NEAR(run.sim.ranks[0].compute_s, 10 * kItemS, 1e-9);
    EXPECT_NEAR(run.sim.ranks[1].compute_s, 30 * kItemS, 1e-9);
}

TEST(SimStalls, rejects_invalid_stalls_and_slowdowns) {
    const double inf = std::numeric_limits<double>::infinity();
    const auto rejected = [](const wq::sim::Config& config) {
        EXPECT_THROW(wq::sim::run(config, 4, [](wq::Transport&, int) {}), wq::ConfigError);
    };
    wq::sim::Config config;
    config.stalls = {{4, 0.0, 1.0}};  // no rank 4 in 4 ranks
    rejected(config);
    config.stalls = {{0, 0.0, inf}};  // rank 0 coordinates: it may not die
    rejected(config);
    config.stalls = {{1, 0.0, 0.0}};
    rejected(config);
    config.stalls = {{1, -1.0, 1.0}};
    rejected(config);
    config.stalls = {{1, 0.0, 1.0}, {1, 0.5, 1.0}};  // overlapping
    rejected(config);
    config.stalls = {};
    config.slowdowns = {{1, 0.5}};
    rejected(config);
    config.slowdowns = {{1, 2.0}, {1, 3.0}};
    rejected(config);
}

}  // namespace
