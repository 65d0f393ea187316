// wq::sim::Network::fifo, the queued model of the default cluster's links: a lone message takes the
// same time as with SimGrid's sharing; messages that meet on a link drain at its bandwidth, first
// come first served; every strategy still delivers every item once, in a makespan close to the
// sharing network's; a platform file is refused.

#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <wq/sim_transport.hpp>
#include <wq/wq.hpp>

#include "sim_test_settings.hpp"

namespace {

constexpr double kItemS = 1e-3;  // the cost of one item at nominal speed

using wq::test::run_sim;  // with the settings of WQ_SIM_TEST_CFG (sim_test_settings.hpp)

wq::sim::Config config_of(wq::sim::Network network) {
    wq::sim::Config config;
    config.network = network;
    return config;
}

// Ranks 1..senders each send one message of `bytes` to rank 0 at time 0; the simulated times at
// which rank 0 took them, in the order taken.
std::vector<double> arrivals(wq::sim::Network network, int senders, std::size_t bytes) {
    std::vector<double> taken;
    (void)run_sim(config_of(network), senders + 1, [&](wq::Transport& transport, int rank) {
        if (rank != 0) {
            transport.send(0, wq::Mailbox::worker, 7, wq::Bytes(bytes));
            return;
        }
        for (int k = 0; k < senders; ++k) {
            (void)transport.receive(wq::Mailbox::worker);
            taken.push_back(wq::sim::now_s());
        }
    });
    return taken;
}

TEST(SimFifoNetwork, a_lone_message_takes_latency_plus_size_over_bandwidth_as_with_sharing) {
    constexpr std::size_t kBytes = 1'000'000;
    const wq::sim::Config config;
    const double wire_s = config.latency_s + static_cast<double>(kBytes) / config.bandwidth_Bps;  // 0.81 ms
    const double fifo_s = arrivals(wq::sim::Network::fifo, 1, kBytes).at(0);
    const double sharing_s = arrivals(wq::sim::Network::sharing, 1, kBytes).at(0);
    EXPECT_GE(fifo_s, wire_s);
    // Both are seen at the receiver's next look after the transfer's end: the same look, or one
    // back-off step apart (at most 200 us + 50 us of overshoot).
    EXPECT_NEAR(fifo_s, sharing_s, 250e-6);
}

TEST(SimFifoNetwork, messages_that_meet_on_a_link_drain_at_its_bandwidth_first_come_first_served) {
    constexpr int kSenders = 8;
    constexpr std::size_t kBytes = 1'000'000;
    const wq::sim::Config config;
    const double transfer_s = static_cast<double>(kBytes) / config.bandwidth_Bps;  // 0.8 ms each
    const std::vector<double> fifo = arrivals(wq::sim::Network::fifo, kSenders, kBytes);
    const std::vector<double> sharing = arrivals(wq::sim::Network::sharing, kSenders, kBytes);
    ASSERT_EQ(fifo.size(), static_cast<std::size_t>(kSenders));
    ASSERT_EQ(sharing.size(), static_cast<std::size_t>(kSenders));
    // Rank 0's link carries 8 MB either way: the last one ends after 8 transfer times. Shared, all
    // end together and rank 0 then takes them one after the other (0.1 ms of receive cost each);
    // queued, it takes each while the next is on the wire, so it is done sooner.
    EXPECT_GE(fifo.back(), kSenders * transfer_s);
    EXPECT_GE(sharing.back(), kSenders * transfer_s);
    EXPECT_LE(fifo.back(), sharing.back());
    // Served one after the other, the first is there after one transfer time (and a look);
    // shared, the first ends with the others.
    EXPECT_LT(fifo.front(), 2 * transfer_s);
    EXPECT_GT(sharing.front(), (kSenders - 1) * transfer_s);
    // Then one a transfer time apart, give or take where rank 0's looks fall (at most 250 us).
    for (int k = 1; k < kSenders; ++k)
        EXPECT_NEAR(fifo[static_cast<std::size_t>(k)] - fifo[static_cast<std::size_t>(k - 1)], transfer_s,
                    250e-6)
            << "message " << k;
}

TEST(SimFifoNetwork, one_senders_messages_arrive_in_order_whatever_their_sizes) {
    constexpr int kMessages = 40;
    std::vector<int> seen;
    (void)run_sim(config_of(wq::sim::Network::fifo), 2, [&](wq::Transport& transport, int rank) {
        if (rank == 1) {
            for (int k = 0; k < kMessages; ++k) {
                wq::Bytes payload(k % 2 == 0 ? 200000 : 8);
                payload[0] = static_cast<std::byte>(k);
                transport.send(0, wq::Mailbox::worker, 7, std::move(payload));
            }
            return;
        }
        for (int k = 0; k < kMessages; ++k)
            seen.push_back(static_cast<int>(transport.receive(wq::Mailbox::worker).payload[0]));
        EXPECT_FALSE(transport.try_receive(wq::Mailbox::worker).has_value());
    });
    ASSERT_EQ(seen.size(), static_cast<std::size_t>(kMessages));
    for (int k = 0; k < kMessages; ++k)
        EXPECT_EQ(seen[static_cast<std::size_t>(k)], k);
}

// A map of `items` items of kItemS at `ranks` ranks over `network`: rank 0 checks each result is in
// its slot; returns the makespan.
double map_makespan(wq::sim::Network network, int ranks, std::size_t items, const wq::Options& options) {
    std::vector<std::size_t> results;
    const wq::sim::Result sim = run_sim(config_of(network), ranks, [&](wq::Transport& transport, int rank) {
        auto got = wq::map(
            transport, items,
            [](std::size_t item) {
                wq::sim::compute(kItemS);
                return item * 3 + 1;
            },
            options);
        if (rank == 0)
            results = std::move(got);
    });
    EXPECT_EQ(results.size(), items);
    for (std::size_t item = 0; item < results.size(); ++item)
        EXPECT_EQ(results[item], item * 3 + 1) << options.strategy.name() << ": item " << item;
    return sim.makespan_s;
}

TEST(SimFifoNetwork, every_strategy_delivers_every_item_once_in_about_the_sharing_networks_makespan) {
    // 1 ms items and small results: the links are far from full, so the two models must agree.
    // Without copies (Options::reissue), whose races with the originals turn on every microsecond,
    // and with a dedicated coordinator: under sharing, SimGrid takes some 11 us over a message from
    // rank 0's worker to its own coordinator, which the fifo network delivers at once (as a memory
    // copy), and master_worker's inline coordinator would show that (docs/SIMULATION.md).
    for (const std::string& strategy : wq::strategy_names()) {
        if (strategy == "auto")
            continue;  // it simulates candidates of its own (sim_choose_test)
        for (const int ranks : {2, 8, 64}) {
            wq::Options options;
            options.strategy = strategy;
            options.reissue = false;
            options.coordinator = wq::CoordinatorMode::dedicated;
            const double fifo_s = map_makespan(wq::sim::Network::fifo, ranks, 1000, options);
            const double sharing_s = map_makespan(wq::sim::Network::sharing, ranks, 1000, options);
            EXPECT_NEAR(fifo_s / sharing_s, 1.0, 0.02) << strategy << " at " << ranks << " ranks";
        }
    }
}

TEST(SimFifoNetwork, is_refused_with_a_platform_file) {
    wq::sim::Config config = config_of(wq::sim::Network::fifo);
    config.platform_file = "any.xml";
    try {
        (void)run_sim(config, 2, [](wq::Transport&, int) {});
        ADD_FAILURE() << "the fifo network ran on a platform file";
    } catch (const wq::ConfigError& e) {
        EXPECT_NE(std::string(e.what()).find("platform file"), std::string::npos) << e.what();
    }
}

}  // namespace
