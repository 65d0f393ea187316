// The adaptive strategy (libwq/src/strategy/adaptive.cpp): every item exactly once and termination
// under random delays and slow ranks at 1..16 in-process ranks; a slow rank's tail moves to the fast
// rank until both are equally busy; and, with either side played by the test, the races of its
// protocol: a release request reaching a rank that has finished, one reaching a rank in mid-item, and
// an answer arriving after the coordinator has said stop.

#include "strategy/adaptive.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <future>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <wq/testing.hpp>
#include <wq/wq.hpp>

namespace {

using namespace std::chrono_literals;
using wq::detail::Tag;
using wq::detail::tag_value;

// Runs `body` on its own thread and waits at most `limit`. On time-out the thread is left behind
// (std::async's future would wait for it in its destructor and hang the test), so `body` must own
// what it touches.
bool finishes_within(std::chrono::seconds limit, std::function<void()> body) {
    auto task = std::make_shared<std::packaged_task<void()>>(std::move(body));
    auto future = task->get_future();
    std::thread([task] { (*task)(); }).detach();
    if (future.wait_for(limit) != std::future_status::ready)
        return false;
    future.get();  // rethrows what the run threw
    return true;
}

// What one run left behind, shared with the watchdog's thread.
struct Outcome {
    explicit Outcome(std::size_t items) : computed(items) {}
    std::vector<std::atomic<int>> computed;
    std::vector<std::uint64_t> results;
    wq::RunReport report;
};

std::uint64_t value_of(std::size_t item) { return item * 2654435761ULL; }

// Runs adaptive over `items` items at `ranks` ranks with `body_wait` of sleep per item (if any), then
// a second short run on the same transports, which fails if the first left a message unreceived.
std::shared_ptr<Outcome> run_adaptive(int ranks, std::size_t items, wq::Options options,
                                      std::chrono::microseconds body_wait = 0us,
                                      const wq::testing::Heterogeneity& heterogeneity = {}) {
    auto outcome = std::make_shared<Outcome>(items);
    options.strategy = "adaptive";
    const bool finished = finishes_within(60s, [outcome, ranks, items, options, body_wait, heterogeneity] {
        wq::run_in_process(ranks, [&](wq::Transport& transport) {
            wq::RunReport report;
            auto values = wq::map(transport, items,
                                  wq::testing::with_heterogeneity(
                                      [&](std::size_t item) {
                                          outcome->computed[item].fetch_add(1);
                                          if (body_wait > 0us)
                                              std::this_thread::sleep_for(body_wait);
                                          return value_of(item);
                                      },
                                      heterogeneity, transport.rank()),
                                  options, &report);
            if (transport.rank() == 0) {
                outcome->results = std::move(values);
                outcome->report = std::move(report);
            }
            wq::Options again;
            again.strategy = "adaptive";
            wq::for_each(
                transport, static_cast<std::size_t>(ranks) + 1, [](std::size_t) {}, again);
        });
    });
    if (!finished) {
        ADD_FAILURE() << "adaptive did not terminate within 60 s at P=" << ranks << " N=" << items;
        return nullptr;
    }
    return outcome;
}

// Every item computed exactly once, its result at its index on rank 0, and the report adds up.
void expect_exactly_once(const Outcome& outcome, int ranks, std::size_t items, const std::string& where) {
    ASSERT_EQ(outcome.results.size(), items) << where;
    for (std::size_t item = 0; item < items; ++item) {
        ASSERT_EQ(outcome.computed[item].load(), 1) << where << " item " << item;
        ASSERT_EQ(outcome.results[item], value_of(item)) << where << " item " << item;
    }
    ASSERT_EQ(outcome.report.ranks.size(), static_cast<std::size_t>(ranks)) << where;
    std::size_t total = 0;
    for (const auto& rank : outcome.report.ranks)
        total += rank.items;
    EXPECT_EQ(total, items) << where;
}

TEST(AdaptiveTest, every_item_exactly_once_under_random_delays_and_slow_ranks) {
    std::mt19937_64 random(20240611);
    std::uniform_real_distribution<double> delay_s(20e-6, 100e-6);
    int runs = 0;
    for (int round = 0; round < 7; ++round) {
        for (int ranks = 1; ranks <= 16; ++ranks) {
            const auto p = static_cast<std::size_t>(ranks);
            for (std::size_t items : {std::size_t{0}, std::size_t{1}, p - 1, p, std::size_t{1000}}) {
                wq::testing::Heterogeneity heterogeneity;
                heterogeneity.random_delay_s = delay_s(random);
                heterogeneity.delay_seed = random();
                // Every other round one rank is 2..8 times slower; its body then takes a little time
                // for the factor to act on.
                auto body_wait = 0us;
                if (round % 2 == 1 && ranks > 1) {
                    heterogeneity.slowdown.assign(p, 1.0);
                    heterogeneity.slowdown[random() % p] = 2.0 + static_cast<double>(random() % 7);
                    body_wait = 10us;
                }
                const std::string where = "round " + std::to_string(round) + " P=" + std::to_string(ranks) +
                                          " N=" + std::to_string(items) + " " + heterogeneity.describe();
                const auto outcome = run_adaptive(ranks, items, wq::Options{}, body_wait, heterogeneity);
                ASSERT_TRUE(outcome) << where;
                expect_exactly_once(*outcome, ranks, items, where);
                ++runs;
            }
        }
    }
    EXPECT_GE(runs, 500);
}

// Busy times of ranks 0 and 1 within `fraction` of the larger.
bool busy_within(const wq::RunReport& report, double fraction) {
    const double a = report.ranks[0].busy_s;
    const double b = report.ranks[1].busy_s;
    return std::abs(a - b) <= fraction * std::max(a, b);
}

TEST(AdaptiveTest, slow_rank_gives_its_tail_to_the_fast_rank_until_both_are_equally_busy) {
    constexpr std::size_t items = 200;
    wq::testing::Heterogeneity heterogeneity;
    heterogeneity.slowdown = {1.0, 4.0};
    const auto outcome = run_adaptive(2, items, wq::Options{}, 200us, heterogeneity);
    ASSERT_TRUE(outcome);
    expect_exactly_once(*outcome, 2, items, "adaptive");
    const auto& report = outcome->report;
    ::testing::Test::RecordProperty("rank0_items", std::to_string(report.ranks[0].items));
    ::testing::Test::RecordProperty(
        "busy_s", std::to_string(report.ranks[0].busy_s) + " " + std::to_string(report.ranks[1].busy_s));
    // Rank 0 is 4 times as fast: all finish together when it computes 4/5 of the items.
    EXPECT_GE(report.ranks[0].items, 130U) << "rank 1 computed " << report.ranks[1].items;
    EXPECT_TRUE(busy_within(report, 0.3))
        << "busy " << report.ranks[0].busy_s << " s and " << report.ranks[1].busy_s << " s";

    // The same run with static blocks fails both properties, so they say something.
    wq::RunReport fixed;
    wq::run_in_process(2, [&](wq::Transport& transport) {
        wq::Options static_options;
        static_options.strategy = "static_block";
        const auto report_here = wq::for_each(
            transport, items,
            wq::testing::with_heterogeneity([](std::size_t) { std::this_thread::sleep_for(200us); },
                                            heterogeneity, transport.rank()),
            static_options);
        if (transport.rank() == 0)
            fixed = report_here;
    });
    EXPECT_EQ(fixed.ranks[0].items, items / 2);
    EXPECT_FALSE(busy_within(fixed, 0.3));
}

TEST(AdaptiveTest, ranks_without_initial_work_terminate) {
    for (int ranks : {2, 5, 16}) {
        for (std::size_t items = 0; items < static_cast<std::size_t>(ranks); ++items) {
            wq::testing::Heterogeneity heterogeneity;
            heterogeneity.random_delay_s = 50e-6;
            heterogeneity.delay_seed = items;
            const std::string where = "P=" + std::to_string(ranks) + " N=" + std::to_string(items);
            const auto outcome = run_adaptive(ranks, items, wq::Options{}, 100us, heterogeneity);
            ASSERT_TRUE(outcome) << where;
            expect_exactly_once(*outcome, ranks, items, where);
            // Blocks of at most one item: nothing can move, and the ranks past N compute nothing.
            for (std::size_t r = items; r < static_cast<std::size_t>(ranks); ++r) {
                EXPECT_EQ(outcome->report.ranks[r].items, 0U) << where << " rank " << r;
            }
        }
    }
}

// ---- The worker side, with the test as coordinator. -------------------------------------------------

// Rank 1 of a two-rank world running Adaptive::work over `items` items; rank 0's mailboxes are the
// test's. Its block is block_of(items, 2, 1), the upper half.
class ScriptedWorker {
public:
    ScriptedWorker(std::size_t items, std::function<void(std::size_t)> body)
        : _world(2), _coordinator(_world, 0), _worker(_world, 1), _items(items), _body(std::move(body)) {
        _options.strategy = "adaptive";
        _thread = std::thread([this] {
            const wq::detail::ComputeFn compute = [this](wq::Range range, wq::detail::RangeTiming&,
                                                         wq::detail::PieceSink& sink) {
                for (std::size_t item = range.first; item < range.end(); ++item)
                    _body(item);
                sink.piece(range, {}, true);
            };
            wq::detail::WorkerContext context(_worker, _items, _options, compute,
                                              wq::detail::WorkerLayout{0, 2}, nullptr);
            wq::detail::Adaptive().work(context);
        });
    }
    ~ScriptedWorker() {
        if (_thread.joinable())
            _thread.join();
    }
    ScriptedWorker(const ScriptedWorker&) = delete;
    ScriptedWorker& operator=(const ScriptedWorker&) = delete;

    void send(Tag tag, wq::Bytes payload) {
        _coordinator.send(1, wq::Mailbox::worker, tag_value(tag), std::move(payload));
    }
    // The next message from the worker, waiting at most 10 s for it.
    wq::Message next() {
        auto message = _coordinator.receive_for(wq::Mailbox::coordinator, 10s);
        if (!message)
            throw std::runtime_error("the scripted worker sent nothing for 10 s");
        return std::move(*message);
    }
    wq::Range next_result() {
        const wq::Message message = next();
        EXPECT_EQ(message.tag, tag_value(Tag::result));
        return wq::detail::ResultPiece::decode(message.payload).range;
    }
    std::vector<wq::Range> next_released() {
        const wq::Message message = next();
        EXPECT_EQ(message.tag, tag_value(Tag::ad_released));
        return wq::detail::RangeList::decode(message.payload).ranges;
    }
    // Tells the worker to stop, waits for it, and checks that no message was left in any mailbox.
    void finish() {
        send(Tag::ad_stop, {});
        _thread.join();
        EXPECT_FALSE(_coordinator.try_receive(wq::Mailbox::coordinator).has_value());
        EXPECT_FALSE(_worker.try_receive(wq::Mailbox::worker).has_value());
    }

private:
    wq::InProcessWorld _world;
    wq::InProcessTransport _coordinator;
    wq::InProcessTransport _worker;
    std::size_t _items;
    std::function<void(std::size_t)> _body;
    wq::Options _options;
    std::thread _thread;
};

TEST(AdaptiveTest, release_request_reaching_a_rank_that_has_just_finished_is_answered_with_nothing) {
    ScriptedWorker worker(4, [](std::size_t) {});
    EXPECT_EQ(worker.next_result(), (wq::Range{2, 1}));
    EXPECT_EQ(worker.next_result(), (wq::Range{3, 1}));
    // The rank has finished its block and waits: the request finds nothing to give, and is answered.
    worker.send(Tag::ad_release, wq::detail::ReleaseAsk{5}.encode());
    EXPECT_TRUE(worker.next_released().empty());
    worker.finish();
}

TEST(AdaptiveTest, release_request_in_mid_item_gives_up_only_unstarted_items_from_the_tail) {
    std::promise<void> started;
    std::promise<void> requested;
    auto requested_future = requested.get_future().share();
    std::vector<std::size_t> order;
    ScriptedWorker worker(10, [&](std::size_t item) {
        order.push_back(item);
        if (item == 5) {  // hold the first item until the request is on its way
            started.set_value();
            requested_future.wait();
        }
    });
    started.get_future().wait();
    worker.send(Tag::ad_release, wq::detail::ReleaseAsk{3}.encode());
    worker.send(Tag::ad_items, wq::detail::RangeList{{wq::Range{0, 2}}}.encode());
    requested.set_value();
    // Item 5 had started, 6..9 had not: the last three leave, item 6 stays, the handed items follow.
    EXPECT_EQ(worker.next_result(), (wq::Range{5, 1}));
    EXPECT_EQ(worker.next_released(), (std::vector<wq::Range>{{7, 3}}));
    EXPECT_EQ(worker.next_result(), (wq::Range{6, 1}));
    EXPECT_EQ(worker.next_result(), (wq::Range{0, 1}));
    EXPECT_EQ(worker.next_result(), (wq::Range{1, 1}));
    worker.finish();
    EXPECT_EQ(order, (std::vector<std::size_t>{5, 6, 0, 1}));
}

// ---- The coordinator side, with the test as the ranks. ----------------------------------------------

class ScriptedCoordinator {
public:
    explicit ScriptedCoordinator(std::size_t items)
        : _world(2),
          _rank0(_world, 0),
          _rank1(_world, 1),
          _context(_rank0, items, _options, wq::detail::WorkerLayout{0, 2}) {
        _options.strategy = "adaptive";
        _role = wq::detail::Adaptive().coordinator_role();
        _role->start(_context);
    }
    void result(int source, std::size_t item) { _role->on_result(_context, source, wq::Range{item, 1}, {}); }
    void released(int source, const std::vector<wq::Range>& ranges) {
        _role->handle(_context, wq::Message{source, tag_value(Tag::ad_released),
                                            wq::detail::RangeList{ranges}.encode()});
    }
    // What the coordinator sent to rank `rank`'s worker since the last call.
    std::vector<wq::Message> sent_to(int rank) {
        auto& transport = rank == 0 ? _rank0 : _rank1;
        std::vector<wq::Message> messages;
        while (auto message = transport.try_receive(wq::Mailbox::worker)) {
            messages.push_back(std::move(*message));
        }
        return messages;
    }

private:
    wq::InProcessWorld _world;
    wq::InProcessTransport _rank0;
    wq::InProcessTransport _rank1;
    wq::Options _options;
    wq::detail::CoordinatorContext _context;
    std::unique_ptr<wq::detail::CoordinatorRole> _role;
};

// Rank 0 computes its block of 10 at 200 us per item while rank 1 reports nothing: when rank 0 runs
// dry, the coordinator asks rank 1 (silent, so slow) to release part of its block. Returns k.
std::size_t drain_rank0_until_release(ScriptedCoordinator& coordinator) {
    for (std::size_t item = 0; item < 10; ++item) {
        std::this_thread::sleep_for(200us);
        coordinator.result(0, item);
    }
    const auto to_rank1 = coordinator.sent_to(1);
    EXPECT_EQ(to_rank1.size(), 1U);
    if (to_rank1.empty())
        return 0;
    EXPECT_EQ(to_rank1[0].tag, tag_value(Tag::ad_release));
    const auto k = wq::detail::ReleaseAsk::decode(to_rank1[0].payload).count;
    EXPECT_GE(k, 1U);
    EXPECT_LE(k, 9U) << "one item of rank 1 may have started";
    return k;
}

TEST(AdaptiveTest, idle_rank_gets_the_released_tail) {
    ScriptedCoordinator coordinator(20);
    const std::size_t k = drain_rank0_until_release(coordinator);
    ASSERT_GE(k, 1U);
    coordinator.released(1, {wq::Range{20 - k, k}});
    // Every released item goes somewhere, and the idle, fast rank 0 gets some.
    std::vector<std::size_t> handed(2, 0);
    for (int rank : {0, 1}) {
        for (const auto& message : coordinator.sent_to(rank)) {
            ASSERT_EQ(message.tag, tag_value(Tag::ad_items)) << "rank " << rank;
            for (const auto& range : wq::detail::RangeList::decode(message.payload).ranges) {
                EXPECT_GE(range.first, 20 - k);
                EXPECT_LE(range.end(), 20U);
                handed[static_cast<std::size_t>(rank)] += range.count;
            }
        }
    }
    EXPECT_EQ(handed[0] + handed[1], k);
    EXPECT_GT(handed[0], 0U);
}

TEST(AdaptiveTest, release_answer_arriving_after_stop_is_consumed_quietly) {
    ScriptedCoordinator coordinator(20);
    ASSERT_GE(drain_rank0_until_release(coordinator), 1U);
    // Rank 1 computes its whole block before it sees the request: the last result makes the
    // coordinator say stop, and the empty answer arrives afterwards.
    for (std::size_t item = 10; item < 20; ++item)
        coordinator.result(1, item);
    for (int rank : {0, 1}) {
        const auto messages = coordinator.sent_to(rank);
        ASSERT_EQ(messages.size(), 1U) << "rank " << rank;
        EXPECT_EQ(messages[0].tag, tag_value(Tag::ad_stop));
    }
    EXPECT_NO_THROW(coordinator.released(1, {}));
    EXPECT_TRUE(coordinator.sent_to(0).empty());
    EXPECT_TRUE(coordinator.sent_to(1).empty());
}

TEST(AdaptiveTest, no_items_stops_at_once) {
    ScriptedCoordinator coordinator(0);
    for (int rank : {0, 1}) {
        const auto messages = coordinator.sent_to(rank);
        ASSERT_EQ(messages.size(), 1U);
        EXPECT_EQ(messages[0].tag, tag_value(Tag::ad_stop));
    }
}

}  // namespace
