// The adaptive strategy (libwq/src/strategy/adaptive.cpp): every item exactly once and termination
// under random delays and slow ranks at 1..16 in-process ranks; a slow rank's tail moves to the rank
// that ran dry; and, with either side played by the test, the races of its protocol: a release
// request reaching a rank that has finished, one reaching a rank in mid-item, and an answer arriving
// after the coordinator has said stop. No test depends on timing: the order of events is forced by
// latches in the body, and the scripted coordinator reads a clock the test drives. (How evenly
// adaptive balances a slowed rank is a benchmark's question: bench/scripts/slowed_rank.py.)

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

#include "observed_transport.hpp"
#include "test_rounds.hpp"

// Options::reissue is off where these tests check what a run computes (each item once, on the rank
// the strategy or the retry chose) or the strategy's own messages: with it on, an idle rank may
// compute a copy of an item another rank holds, delivered once all the same (reissue_test.cpp).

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
    options.reissue = false;  // each item computed once (see the note at the top)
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
    for (int round = 0; round < wq::test::test_rounds(7); ++round) {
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
    std::printf("%d runs\n", runs);
}

// Over a whole run: rank 1's first item (100 of 200) ends only once the coordinator has asked rank 1
// to release items. It surely asks: rank 1 reports nothing, so once rank 0 runs dry rank 1 is the
// only rank with items to spare. Rank 1 answers before its next item with at least one of the 99 it
// has not started, and the coordinator hands them out (to whom depends on the estimates, which depend
// on time: adaptive_test's scripted coordinator checks that with a clock of its own).
TEST(AdaptiveTest, a_silent_rank_is_asked_and_releases_items_that_are_handed_out) {
    constexpr std::size_t items = 200;
    auto outcome = std::make_shared<Outcome>(items);
    const bool finished = finishes_within(60s, [outcome] {
        wq::test::Flag asked;
        const auto observe = wq::test::set_when_sent(asked, 0, 1, tag_value(Tag::ad_release));
        wq::test::run_in_process_observed(2, observe, [&](wq::Transport& transport) {
            wq::Options options;
            options.reissue = false;  // exactly-once computation and the strategy's own protocol: see the note at the top
            options.strategy = "adaptive";
            options.trace = true;
            wq::RunReport report;
            auto values = wq::map(
                transport, items,
                [&](std::size_t item) {
                    outcome->computed[item].fetch_add(1);
                    if (item == items / 2) {
                        asked.wait("the coordinator's release request to rank 1");
                    }
                    return value_of(item);
                },
                options, &report);
            if (transport.rank() == 0) {
                outcome->results = std::move(values);
                outcome->report = std::move(report);
            }
        });
    });
    ASSERT_TRUE(finished) << "adaptive did not terminate within 60 s";
    expect_exactly_once(*outcome, 2, items, "adaptive");
    std::size_t released_by_rank1 = 0;
    for (const wq::TraceEvent& e : outcome->report.events) {
        if (e.kind == wq::TraceKind::reassign && e.from == 1) {
            EXPECT_FALSE(e.first <= items / 2 && items / 2 < e.first + e.count)
                << "item 100 had started: it cannot move";
            released_by_rank1 += e.count;
        }
    }
    EXPECT_GE(released_by_rank1, 1U);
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
        _options.reissue = false;  // the protocol itself (see the note at the top)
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

// The rebalancing coordinator of rank 0 with the test as both ranks and as its clock: the coordinator
// sees time pass only when the test advances it, so its estimates, and so its requests, are the
// same on every machine.
class ScriptedCoordinator {
public:
    explicit ScriptedCoordinator(std::size_t items)
        : _world(2),
          _rank0(_world, 0),
          _rank1(_world, 1),
          _context(_rank0, items, _options, wq::detail::WorkerLayout{0, 2}) {
        _options.strategy = "adaptive";
        _options.reissue = false;  // the protocol itself (see the note at the top)
        _role = wq::detail::make_rebalancer([this] { return _now; });
        _role->start(_context);
    }
    void advance(std::chrono::microseconds time) { _now += time; }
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
    wq::detail::Clock::time_point _now{};
    wq::InProcessWorld _world;
    wq::InProcessTransport _rank0;
    wq::InProcessTransport _rank1;
    wq::Options _options;
    wq::detail::CoordinatorContext _context;
    std::unique_ptr<wq::detail::CoordinatorRole> _role;
};

// Rank 0 computes its block of 10 (items 0..9 of 20) at 200 us per item on the coordinator's clock
// while rank 1 reports nothing. After rank 0's second result rank 1 has been silent for 400 us, so its
// estimate is 400 us per item: it would finish at 4 ms, rank 0 at 1.6 ms, both together at
// 18 / (1/200 + 1/400 us) = 2.4 ms, i.e. with 2.4 ms / 400 us = 6 of rank 1's 10 items. The spread
// (2.4 ms) is above the threshold (0.8 ms): the coordinator asks rank 1 for the other 4, once; with
// that request in flight it asks for nothing more.
void drain_rank0_until_release(ScriptedCoordinator& coordinator) {
    for (std::size_t item = 0; item < 10; ++item) {
        coordinator.advance(200us);
        coordinator.result(0, item);
        const auto to_rank1 = coordinator.sent_to(1);
        EXPECT_TRUE(coordinator.sent_to(0).empty()) << "after item " << item;
        if (item != 1) {
            EXPECT_TRUE(to_rank1.empty()) << "after item " << item;
            continue;
        }
        ASSERT_EQ(to_rank1.size(), 1U);
        EXPECT_EQ(to_rank1[0].tag, tag_value(Tag::ad_release));
        EXPECT_EQ(wq::detail::ReleaseAsk::decode(to_rank1[0].payload).count, 4U);
    }
}

TEST(AdaptiveTest, the_silent_rank_is_asked_once_for_its_excess) {
    ScriptedCoordinator coordinator(20);
    drain_rank0_until_release(coordinator);
}

// Rank 1 releases the 4 items 16..19 when rank 0 has finished its block: rank 0, idle, is the earliest
// to finish, and the level it fills to (4 items x 200 us = 0.8 ms) stays below rank 1's predicted
// finish (6 items x 2 ms of silence each), so all 4 go to rank 0 in one message. Rank 1 moved 1.6 ms
// ago, less than it must settle (8 of its item times), so nothing more is asked of it.
TEST(AdaptiveTest, idle_rank_gets_the_released_tail) {
    ScriptedCoordinator coordinator(20);
    drain_rank0_until_release(coordinator);
    coordinator.released(1, {wq::Range{16, 4}});
    const auto to_rank0 = coordinator.sent_to(0);
    ASSERT_EQ(to_rank0.size(), 1U);
    EXPECT_EQ(to_rank0[0].tag, tag_value(Tag::ad_items));
    EXPECT_EQ(wq::detail::RangeList::decode(to_rank0[0].payload).ranges, (std::vector<wq::Range>{{16, 4}}));
    EXPECT_TRUE(coordinator.sent_to(1).empty());
}

TEST(AdaptiveTest, release_answer_arriving_after_stop_is_consumed_quietly) {
    ScriptedCoordinator coordinator(20);
    drain_rank0_until_release(coordinator);
    // Rank 1 computes its whole block before it sees the request: the last result makes the
    // coordinator say stop, and the empty answer arrives afterwards.
    for (std::size_t item = 10; item < 20; ++item) {
        coordinator.advance(200us);
        coordinator.result(1, item);
    }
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
