// Every strategy over the Boost.MPI transport, run at 1, 2, 3 and 4 ranks and at every MPI threading
// level (CMakeLists.txt registers it with --mpi-threading): every item is computed exactly once and
// lands at its index on rank 0, wherever the coordinator runs; an exception on one rank ends the run
// on all; ranks with different configurations are detected.

#include <chrono>
#include <cstdlib>
#include <functional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <boost/mpi/collectives.hpp>
#include <boost/mpi/environment.hpp>
#include <gtest/gtest.h>
#include <shared_transport.hpp>
#include <wq_test_support.hpp>

#include <wq/wq.hpp>

namespace {

std::vector<std::pair<std::string, std::string>> strategy_and_policies() {
    std::vector<std::pair<std::string, std::string>> cases;
    for (const auto& strategy : wq::strategy_names()) {
        if (strategy != "master_worker") {
            cases.emplace_back(strategy, "fac2");
            continue;
        }
        for (const char* chunk : {"ss", "fixed:4", "gss", "tss", "fac2", "awf-b", "awf-c", "af"}) {
            cases.emplace_back(strategy, chunk);
        }
    }
    return cases;
}

// Counts, over all ranks, how often each item was computed, and checks the results on rank 0.
void check_exactly_once(const std::string& strategy, const std::string& chunk, std::size_t items,
                        wq::CoordinatorMode mode = wq::CoordinatorMode::automatic, int group_size = 0) {
    const boost::mpi::communicator world;
    wq::MpiTransport& transport = wq::test::shared_transport();
    wq::Options options;
    options.strategy = strategy;
    options.chunk = chunk;
    options.coordinator = mode;
    options.group_size = group_size;
    std::vector<int> computed(items, 0);
    const auto results = wq::map(
        transport, items,
        [&](std::size_t item) {
            ++computed[item];
            return static_cast<std::uint64_t>(item) * 7919U;
        },
        options);
    std::vector<int> total(items, 0);
    if (items != 0)
        boost::mpi::reduce(world, computed.data(), static_cast<int>(items), total.data(), std::plus<>(), 0);
    if (world.rank() != 0) {
        EXPECT_TRUE(results.empty());
        return;
    }
    ASSERT_EQ(results.size(), items);
    for (std::size_t item = 0; item < items; ++item) {
        // Re-issue is on (the default): computed at least once, delivered once (the results below).
        ASSERT_GE(total[item], 1) << strategy << "/" << chunk << " N=" << items << " G=" << group_size
                                  << " coordinator " << wq::coordinator_mode_name(mode) << " item " << item;
        ASSERT_EQ(results[item], item * 7919U) << strategy << "/" << chunk << " item " << item;
    }
}

TEST(MpiStrategies, every_item_exactly_once_at_awkward_sizes) {
    const auto p = static_cast<std::size_t>(wq::test::world_size());
    for (const auto& [strategy, chunk] : strategy_and_policies()) {
        for (std::size_t items : {std::size_t{0}, std::size_t{1}, p - 1, p, std::size_t{101}}) {
            check_exactly_once(strategy, chunk, items);
        }
    }
}

TEST(MpiStrategies, hundred_thousand_empty_items) {
    for (const auto& [strategy, chunk] : strategy_and_policies()) {
        if (chunk == "ss" || chunk == "fixed:4")
            continue;  // 100000 round trips: covered in-process
        const boost::mpi::communicator world;
        wq::MpiTransport& transport = wq::test::shared_transport();
        wq::Options options;
        options.strategy = strategy;
        options.chunk = chunk;
        std::size_t mine = 0;
        const wq::RunReport report = wq::for_each(
            transport, 100000, [&](std::size_t) { ++mine; }, options);
        const std::size_t all = boost::mpi::all_reduce(world, mine, std::plus<>());
        EXPECT_EQ(all, 100000U) << strategy << "/" << chunk;
        if (world.rank() == 0) {
            std::size_t reported = 0;
            for (const auto& rank : report.ranks)
                reported += rank.items - rank.duplicate_items;  // copies (Options::reissue) once
            EXPECT_EQ(reported, 100000U) << strategy << "/" << chunk;
        }
    }
}

// The coordinator modes this MPI allows: on a thread only with MPI_THREAD_MULTIPLE; inline always;
// dedicated from 2 ranks on.
TEST(MpiStrategies, every_item_exactly_once_wherever_the_coordinator_runs) {
    const boost::mpi::communicator world;
    std::vector<wq::CoordinatorMode> modes = {wq::CoordinatorMode::inline_};
    if (wq::MpiTransport(world).supports_threads())
        modes.push_back(wq::CoordinatorMode::thread);
    if (world.size() >= 2)
        modes.push_back(wq::CoordinatorMode::dedicated);
    for (const auto mode : modes) {
        for (const auto& [strategy, chunk] : strategy_and_policies())
            check_exactly_once(strategy, chunk, 101, mode);
    }
}

// master_worker with groups of 2 (Options::group_size): at 1 rank one group of one, at 3 a last
// group of one, at 4 two leaders; in dedicated mode the groups are of ranks 1..P-1.
TEST(MpiStrategies, master_worker_in_groups_of_2_computes_every_item_once) {
    const boost::mpi::communicator world;
    const auto p = static_cast<std::size_t>(world.size());
    std::vector<wq::CoordinatorMode> modes = {wq::CoordinatorMode::inline_};
    if (wq::MpiTransport(world).supports_threads())
        modes.push_back(wq::CoordinatorMode::thread);
    if (world.size() >= 2)
        modes.push_back(wq::CoordinatorMode::dedicated);
    for (const auto mode : modes) {
        for (const char* chunk : {"ss", "fixed:4", "gss", "tss", "fac2", "awf-b", "awf-c", "af"}) {
            for (std::size_t items : {std::size_t{0}, std::size_t{1}, p, std::size_t{101}})
                check_exactly_once("master_worker", chunk, items, mode, 2);
        }
    }
}

TEST(MpiErrors, a_throwing_body_in_groups_of_2_ends_the_run_on_all_ranks) {
    const boost::mpi::communicator world;
    wq::MpiTransport& transport = wq::test::shared_transport();
    wq::Options options;
    options.group_size = 2;
    std::string caught;
    try {
        wq::for_each(
            transport, 64,
            [&](std::size_t item) {
                if (item == 40)
                    throw std::runtime_error("item 40 refuses");
            },
            options);
    } catch (const wq::RemoteError& e) {
        caught = std::string("remote: ") + e.what();
    } catch (const wq::AbortedError& e) {
        caught = std::string("aborted: ") + e.what();
    }
    EXPECT_NE(caught.find("item 40 refuses"), std::string::npos) << caught;
    EXPECT_EQ(caught.rfind(world.rank() == 0 ? "remote: " : "aborted: ", 0), 0U) << caught;
    // The transport is fit for the next run.
    check_exactly_once("master_worker", "gss", 50, wq::CoordinatorMode::automatic, 2);
}

TEST(MpiTransport, threading_level_and_probe_are_what_was_asked_for) {
    const boost::mpi::communicator world;
    wq::MpiTransport transport(world);
    EXPECT_EQ(transport.supports_threads(),
              boost::mpi::environment::thread_level() == boost::mpi::threading::multiple);
    const char* probe = std::getenv("WQ_MPI_PROBE");
    const bool plain = probe != nullptr && std::string_view(probe) == "plain";
    EXPECT_EQ(transport.probe(), plain ? wq::MpiTransport::Probe::plain : wq::MpiTransport::Probe::matched);
    wq::RunReport report;
    (void)wq::map(
        transport, 10, [](std::size_t item) { return item; }, wq::Options{}, &report);
    EXPECT_EQ(report.coordinator,
              transport.supports_threads() ? wq::CoordinatorMode::thread : wq::CoordinatorMode::inline_);
}

// Every item of the last rank throws, and so does item 40 wherever it runs (in case the last rank
// gets no item: which items a rank computes depends on the strategy and, for the dynamic ones, on
// time). Every rank learns of the first error to reach rank 0, naming a rank that threw; the ranks
// agree afterwards on which threw.
TEST(MpiErrors, a_throwing_body_ends_the_run_on_all_ranks) {
    const boost::mpi::communicator world;
    const int last = world.size() - 1;
    for (const auto& strategy : wq::strategy_names()) {
        wq::MpiTransport transport(world);
        wq::Options options;
        options.strategy = strategy;
        std::string caught;
        bool threw_here = false;
        try {
            wq::for_each(
                transport, 64,
                [&](std::size_t item) {
                    if (item == 40 || world.rank() == last) {
                        threw_here = true;
                        throw std::runtime_error("disk on fire");
                    }
                },
                options);
        } catch (const wq::RemoteError& e) {
            caught = std::string("remote: ") + e.what();
        } catch (const wq::AbortedError& e) {
            caught = std::string("aborted: ") + e.what();
        }
        std::vector<int> threw;
        boost::mpi::all_gather(world, threw_here ? 1 : 0, threw);
        bool names_a_thrower = false;
        for (int rank = 0; rank < world.size(); ++rank) {
            if (threw[static_cast<std::size_t>(rank)] != 0 &&
                caught.find("rank " + std::to_string(rank) + ":") != std::string::npos) {
                names_a_thrower = true;
            }
        }
        EXPECT_NE(caught.find("disk on fire"), std::string::npos) << strategy << ": '" << caught << "'";
        EXPECT_TRUE(names_a_thrower) << strategy << ": " << caught;
        EXPECT_EQ(caught.rfind(world.rank() == 0 ? "remote: " : "aborted: ", 0), 0U)
            << strategy << ": " << caught;
    }
}

TEST(MpiErrors, ranks_with_different_configurations_are_reported_on_all) {
    WQ_REQUIRE_RANKS(2);
    const boost::mpi::communicator world;
    wq::MpiTransport transport(world);
    wq::Options options;
    options.fingerprint = world.rank() == 1 ? "width=64" : "width=32";
    std::string caught;
    try {
        wq::for_each(
            transport, 10, [](std::size_t) {}, options);
    } catch (const wq::ConfigError& e) {
        caught = e.what();
    }
    EXPECT_NE(caught.find("rank 1 has 'width=64'"), std::string::npos) << caught;
}

TEST(MpiTransport, a_run_after_an_aborted_run_on_the_same_transport_works) {
    const boost::mpi::communicator world;
    wq::MpiTransport transport(world);
    bool threw = false;
    try {
        wq::for_each(transport, 40, [](std::size_t item) {
            if (item == 3)
                throw std::runtime_error("first run fails");
        });
    } catch (const wq::Error& e) {
        threw = std::string_view(e.what()).find("first run fails") != std::string_view::npos;
    }
    EXPECT_TRUE(threw) << "the first run must end with the item's error on every rank";
    const auto values = wq::map(transport, 40, [](std::size_t item) { return static_cast<int>(item); });
    if (world.rank() == 0) {
        ASSERT_EQ(values.size(), 40U);
        EXPECT_EQ(values[39], 39);
    }
}

}  // namespace
