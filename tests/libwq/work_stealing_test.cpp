// Tests of the work_stealing strategy: the split of a victim's range and the choice of victims as pure
// pieces; the protocol message by message, with one real worker and the other ranks scripted; and
// whole runs on the in-process transport under random delays and slow ranks, each watched by a
// watchdog so that a hang fails the test instead of stalling it. No test depends on timing: where a
// property needs an order of events (a steal request arriving while the victim computes), a latch in
// the body forces it.

#include "strategy/work_stealing.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <future>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <wq/inprocess_transport.hpp>
#include <wq/testing.hpp>
#include <wq/wq.hpp>

#include "observed_transport.hpp"
#include "strategy/steal_victim.hpp"
#include "test_rounds.hpp"

// Options::reissue is off where these tests check what a run computes (each item once, on the rank
// the strategy or the retry chose) or the strategy's own messages: with it on, an idle rank may
// compute a copy of an item another rank holds, delivered once all the same (reissue_test.cpp).

namespace {

using namespace std::chrono_literals;
using wq::Mailbox;
using wq::Range;
using wq::detail::Tag;
using wq::detail::tag_value;
using wq::detail::VictimSelector;

// Runs `fn` on its own thread and waits at most `limit`. A run that hangs cannot be stopped from
// outside, so the watchdog reports the failure and ends the process rather than letting it hang.
void within(std::chrono::seconds limit, const std::string& what, const std::function<void()>& fn) {
    auto done = std::async(std::launch::async, fn);
    if (done.wait_for(limit) == std::future_status::timeout) {
        ADD_FAILURE() << what << " did not end within " << limit.count() << " s";
        std::fflush(stdout);
        std::abort();
    }
    done.get();
}

// ---- The split. ------------------------------------------------------------------------------------

TEST(WorkStealingTest, steals_back_half) {
    using wq::detail::split_back_half;
    EXPECT_EQ(split_back_half(Range{0, 10}).kept, (Range{0, 5}));
    EXPECT_EQ(split_back_half(Range{0, 10}).stolen, (Range{5, 5}));
    EXPECT_EQ(split_back_half(Range{20, 11}).kept, (Range{20, 6}));  // the victim keeps the larger front
    EXPECT_EQ(split_back_half(Range{20, 11}).stolen, (Range{26, 5}));
    EXPECT_EQ(split_back_half(Range{7, 2}).kept, (Range{7, 1}));
    EXPECT_EQ(split_back_half(Range{7, 2}).stolen, (Range{8, 1}));
    EXPECT_EQ(split_back_half(Range{7, 3}).stolen, (Range{9, 1}));
    // A lone item goes to the idle thief.
    EXPECT_EQ(split_back_half(Range{7, 1}).stolen, (Range{7, 1}));
    EXPECT_TRUE(split_back_half(Range{7, 1}).kept.empty());
    // Nothing to give.
    EXPECT_TRUE(split_back_half(Range{7, 0}).stolen.empty());
    EXPECT_TRUE(split_back_half(Range{7, 0}).kept.empty());
    // Every item stays exactly once, and the stolen part is the back.
    for (std::size_t count = 0; count < 100; ++count) {
        const auto split = split_back_half(Range{3, count});
        EXPECT_EQ(split.kept.first, 3U);
        EXPECT_EQ(split.kept.end(), split.stolen.first);
        EXPECT_EQ(split.stolen.end(), 3 + count);
        EXPECT_LE(split.stolen.count, split.kept.count + 1);
    }
}

// ---- The victims. ----------------------------------------------------------------------------------

TEST(VictimSelectorTest, random_victims_are_uniform_over_the_others) {
    for (int ranks = 2; ranks <= 16; ++ranks) {
        for (int rank = 0; rank < ranks; ++rank) {
            VictimSelector selector(rank, ranks, 42);
            std::vector<int> hits(static_cast<std::size_t>(ranks), 0);
            const int draws = 400 * (ranks - 1);
            for (int i = 0; i < draws; ++i) {
                const int victim = selector.next();
                ASSERT_GE(victim, 0);
                ASSERT_LT(victim, ranks);
                ++hits[static_cast<std::size_t>(victim)];
                selector.record(victim, 0, 0);
            }
            EXPECT_EQ(hits[static_cast<std::size_t>(rank)], 0) << "rank " << rank << " robbed itself";
            for (int other = 0; other < ranks; ++other) {
                if (other == rank) {
                    continue;
                }
                EXPECT_GT(hits[static_cast<std::size_t>(other)], 300) << "P=" << ranks << " rank " << rank;
                EXPECT_LT(hits[static_cast<std::size_t>(other)], 500) << "P=" << ranks << " rank " << rank;
            }
        }
    }
}

TEST(VictimSelectorTest, victims_are_reproducible_from_seed_and_rank) {
    const auto sequence = [](int rank, std::uint64_t seed) {
        VictimSelector selector(rank, 16, seed);
        std::vector<int> victims;
        for (int i = 0; i < 64; ++i) {
            victims.push_back(selector.next());
            selector.record(victims.back(), 0, 0);
        }
        return victims;
    };
    EXPECT_EQ(sequence(3, 7), sequence(3, 7));
    EXPECT_NE(sequence(3, 7), sequence(3, 8));
    EXPECT_NE(sequence(3, 7), sequence(4, 7));
}

TEST(VictimSelectorTest, returns_to_a_victim_that_kept_work) {
    VictimSelector selector(0, 8, 1);
    selector.record(5, 10, 9);  // rank 5 gave 10 items and still has 9: it is slower; rob it again
    for (int i = 0; i < 5; ++i) {
        EXPECT_EQ(selector.next(), 5);
    }
    selector.record(5, 4, 0);  // it gave its last items: look elsewhere
    int fives = 0;
    for (int i = 0; i < 70; ++i) {
        const int victim = selector.next();
        fives += victim == 5 ? 1 : 0;
        selector.record(victim, 0, 0);
    }
    EXPECT_LT(fives, 30) << "after an empty-handed victim, victims are random again";
    selector.record(2, 3, 1);
    EXPECT_EQ(selector.next(), 2);
    selector.record(2, 0, 0);  // the last victim had nothing after all
    EXPECT_EQ(selector.failures(), 1U);
}

TEST(VictimSelectorTest, backs_off_exponentially_after_bounded_failures) {
    VictimSelector selector(1, 4, 0);
    for (int i = 0; i < 8; ++i) {  // 2(Q+1) = 8 free attempts with Q = 3 victims
        EXPECT_EQ(selector.pause(), 0us) << i;
        selector.record(selector.next(), 0, 0);
    }
    for (auto expected : {50us, 100us, 200us, 400us, 800us, 1000us, 1000us}) {
        EXPECT_EQ(selector.pause(), expected);
        selector.record(selector.next(), 0, 0);
    }
    for (int i = 0; i < 100; ++i) {
        selector.record(selector.next(), 0, 0);
    }
    EXPECT_EQ(selector.pause(), VictimSelector::kPauseMax);
    selector.record(2, 1, 0);  // a success resets the count
    EXPECT_EQ(selector.pause(), 0us);
    EXPECT_EQ(selector.failures(), 0U);
}

TEST(VictimSelectorTest, at_many_ranks_the_pauses_begin_after_at_most_64_failures) {
    VictimSelector selector(5, 4096, 0);  // 2(Q+1) would be 8192
    for (std::size_t i = 0; i < VictimSelector::kMaxFreeFailures; ++i) {
        EXPECT_EQ(selector.pause(), 0us) << i;
        selector.record(selector.next(), 0, 0);
    }
    EXPECT_EQ(selector.pause(), VictimSelector::kPauseMin);
}

// ---- The protocol, message by message. ---------------------------------------------------------------

// One real work_stealing worker on rank `worker` of an in-process world; the test plays every other
// rank and rank 0's coordinator through their transports. If the script fails, the worker is unwound
// with the engine's abort message so that no thread is left waiting.
class Script {
public:
    Script(int ranks, int worker, std::size_t items)
        : _world(ranks), _worker(worker), _items(items), _computed(items) {
        for (int rank = 0; rank < ranks; ++rank) {
            _transports.push_back(std::make_unique<wq::InProcessTransport>(_world, rank));
        }
        _options.strategy = "work_stealing";
        _options.reissue = false;  // the protocol itself, message by message (see the note at the top)
    }
    Script(const Script&) = delete;
    Script& operator=(const Script&) = delete;

    ~Script() {
        if (!_running.valid()) {
            return;
        }
        at(0).send(_worker, Mailbox::worker, tag_value(Tag::abort),
                   wq::detail::Failure{0, "the script failed"}.encode());
        if (_running.wait_for(10s) == std::future_status::timeout) {
            std::abort();
        }
    }

    // `hook` runs in the worker's body before each item it computes (to hold an item until the script
    // has sent something); call before start_worker().
    void on_item(std::function<void(std::size_t)> hook) { _on_item = std::move(hook); }

    // Runs the worker as the engine does after `go`.
    void start_worker() {
        _running = std::async(std::launch::async, [this] {
            const wq::detail::ComputeFn compute = [this](Range range, wq::detail::RangeTiming&,
                                                         wq::detail::PieceSink& sink) {
                for (std::size_t item = range.first; item < range.end(); ++item) {
                    if (_on_item) {
                        _on_item(item);
                    }
                    _computed[item].fetch_add(1);
                }
                sink.piece(range, {}, true);
            };
            wq::detail::WorkerContext context(at(_worker), _items, _options, compute,
                                              wq::detail::WorkerLayout{0, _world.size()}, nullptr);
            try {
                wq::detail::WorkStealing().work(context);
            } catch (const wq::detail::Unwind&) {
                throw std::runtime_error("the worker was unwound");
            }
        });
    }

    // Waits for the worker to return after its release.
    void finish() {
        if (_running.wait_for(10s) == std::future_status::timeout) {
            fail("the worker did not return after release");
        }
        auto running = std::move(_running);
        running.get();
    }

    // True while the worker has not returned.
    [[nodiscard]] bool worker_running() const {
        return _running.valid() && _running.wait_for(0s) == std::future_status::timeout;
    }

    wq::Transport& at(int rank) { return *_transports[static_cast<std::size_t>(rank)]; }
    [[nodiscard]] int computed(std::size_t item) const { return _computed[item].load(); }

    // The next message in `box` of `rank`, which must have `tag` and come from the worker.
    wq::Message expect(int rank, Mailbox box, int tag) {
        auto message = at(rank).receive_for(box, 10s);
        if (!message) {
            fail("nothing arrived at rank " + std::to_string(rank) + " (expected tag " + std::to_string(tag) +
                 ")");
        }
        if (message->tag != tag || message->source != _worker) {
            fail("rank " + std::to_string(rank) + " expected tag " + std::to_string(tag) + " from rank " +
                 std::to_string(_worker) + " but got tag " + std::to_string(message->tag) + " from rank " +
                 std::to_string(message->source));
        }
        return std::move(*message);
    }
    void expect_reply(int thief, Range stolen, std::uint64_t kept) {
        const wq::Message message = expect(thief, Mailbox::worker, tag_value(Tag::ws_steal_reply));
        const auto reply = wq::detail::StealReply::decode(message.payload);
        EXPECT_EQ(reply.stolen, stolen) << "reply to rank " << thief;
        EXPECT_EQ(reply.kept, kept) << "reply to rank " << thief;
    }
    void expect_result(Range range) {
        const wq::Message message = expect(0, Mailbox::coordinator, tag_value(Tag::result));
        EXPECT_EQ(wq::detail::ResultPiece::decode(message.payload).range, range);
    }
    // The next steal request of the worker, to any scripted rank; returns the rank it asked.
    int expect_request() {
        const auto deadline = std::chrono::steady_clock::now() + 10s;
        while (std::chrono::steady_clock::now() < deadline) {
            for (int rank = 0; rank < _world.size(); ++rank) {
                if (rank == _worker) {
                    continue;
                }
                if (auto message = at(rank).try_receive(Mailbox::worker)) {
                    if (message->tag != tag_value(Tag::ws_steal_request) || message->source != _worker) {
                        fail("expected a steal request, got tag " + std::to_string(message->tag));
                    }
                    return rank;
                }
            }
            std::this_thread::sleep_for(20us);
        }
        fail("the worker asked nobody for work");
    }
    // True if nothing arrives in `box` of `rank` within `wait`.
    bool silent(int rank, Mailbox box, std::chrono::milliseconds wait) {
        return !at(rank).receive_for(box, wait);
    }

    // Rank `from` sends `tag` to the worker (from rank 0, it plays the coordinator).
    void send(int from, Tag tag) { at(from).send(_worker, Mailbox::worker, tag_value(tag), {}); }
    void reply(int from, Range stolen, std::uint64_t kept) {
        at(from).send(_worker, Mailbox::worker, tag_value(Tag::ws_steal_reply),
                      wq::detail::StealReply{stolen, kept}.encode());
    }

    // Ends a run in which the worker's steal request to `asked` is still unanswered: terminate, the
    // empty reply, the worker's quiet, release; then nothing of the run may be left in a mailbox.
    void end_with_request_unanswered(int asked) {
        send(0, Tag::ws_terminate);
        reply(asked, Range{}, 0);
        (void)expect(0, Mailbox::coordinator, tag_value(Tag::ws_quiet));
        send(0, Tag::ws_release);
        finish();
        expect_all_mailboxes_empty();
    }

    // Every mailbox of the world is empty: nothing of the run is left for the next one.
    void expect_all_mailboxes_empty() {
        for (int rank = 0; rank < _world.size(); ++rank) {
            for (Mailbox box : {Mailbox::coordinator, Mailbox::worker}) {
                auto message = at(rank).try_receive(box);
                EXPECT_FALSE(message)
                    << "rank " << rank << " mailbox " << int(box) << " still holds tag " << message->tag;
            }
        }
    }

private:
    [[noreturn]] static void fail(const std::string& what) { throw std::runtime_error(what); }

    wq::InProcessWorld _world;
    std::vector<std::unique_ptr<wq::InProcessTransport>> _transports;
    int _worker;
    std::size_t _items;
    wq::Options _options;
    std::vector<std::atomic<int>> _computed;
    std::function<void(std::size_t)> _on_item;
    std::future<void> _running;
};

// Two thieves on one victim; a victim that has terminated and is quiet still answers.
TEST(WorkStealingProtocol, victim_splits_for_two_thieves_and_answers_after_terminate) {
    within(60s, "the scripted run", [] {
        Script script(3, 1, 30);  // rank 1 owns items 10..19
        // Both requests are waiting before rank 1 starts: it answers them before its first item.
        script.send(0, Tag::ws_steal_request);
        script.send(2, Tag::ws_steal_request);
        script.start_worker();
        (void)script.expect(0, Mailbox::coordinator, tag_value(Tag::ws_ready));
        script.expect_reply(0, Range{15, 5}, 5);  // the back half of 10..19
        script.expect_reply(2, Range{13, 2}, 3);  // the back half of what was left, 10..14
        for (std::size_t item = 10; item < 13; ++item) {
            script.expect_result(Range{item, 1});
        }

        // Dry, but no stealing before start.
        EXPECT_TRUE(script.silent(0, Mailbox::worker, 30ms));
        EXPECT_TRUE(script.silent(2, Mailbox::worker, 0ms));
        script.send(0, Tag::ws_start);
        for (int i = 0; i < 3; ++i) {
            script.reply(script.expect_request(), Range{}, 0);
        }

        // A request crossing terminate: the worker must wait for the reply before it is quiet.
        const int asked = script.expect_request();
        script.send(0, Tag::ws_terminate);
        EXPECT_TRUE(script.silent(0, Mailbox::coordinator, 30ms)) << "quiet before the reply was in";
        script.reply(asked, Range{}, 0);
        (void)script.expect(0, Mailbox::coordinator, tag_value(Tag::ws_quiet));

        // Quiet and waiting for release: it still answers, with nothing.
        script.at(2).send(1, Mailbox::worker, tag_value(Tag::ws_steal_request), {});
        script.expect_reply(2, Range{}, 0);
        EXPECT_TRUE(script.worker_running()) << "returned before release";
        script.send(0, Tag::ws_release);
        script.finish();
        script.expect_all_mailboxes_empty();
        for (std::size_t item = 0; item < 30; ++item) {
            EXPECT_EQ(script.computed(item), item >= 10 && item < 13 ? 1 : 0) << item;
        }
    });
}

// A stolen range becomes the thief's own; a thief with no work waits for start or terminate.
TEST(WorkStealingProtocol, thief_computes_what_it_stole) {
    within(60s, "the scripted run", [] {
        Script script(2, 1, 2);  // rank 1 owns item 1
        script.start_worker();
        (void)script.expect(0, Mailbox::coordinator, tag_value(Tag::ws_ready));
        script.expect_result(Range{1, 1});
        script.send(0, Tag::ws_start);
        EXPECT_EQ(script.expect_request(), 0);
        script.reply(0, Range{0, 1}, 0);  // rank 0 gives its lone item
        script.expect_result(Range{0, 1});
        EXPECT_EQ(script.expect_request(), 0);
        script.end_with_request_unanswered(0);
        EXPECT_EQ(script.computed(0), 1);
        EXPECT_EQ(script.computed(1), 1);
    });
}

// A steal request that arrives while the victim computes is answered when the item ends, with the
// back half of what has not started. P=2: the worker, rank 1, owns items 2..3 of 4 (or item 1 of 2);
// the request from rank 0 is sent while the worker's body holds item 2 (or 1), so rank 0 gets item 3
// (or nothing: the victim was on its last item).
TEST(WorkStealingProtocol, a_request_during_the_victims_item_gets_the_unstarted_back_half) {
    for (const std::size_t items : {std::size_t{4}, std::size_t{2}}) {
        within(60s, "N=" + std::to_string(items), [items] {
            const std::size_t held = items / 2;  // rank 1's first item
            const bool last = items == 2;
            wq::test::Flag entered;
            wq::test::Flag requested;
            Script script(2, 1, items);
            script.on_item([&](std::size_t item) {
                if (item == held) {
                    entered.set();
                    requested.wait("the script's steal request");
                }
            });
            script.start_worker();
            (void)script.expect(0, Mailbox::coordinator, tag_value(Tag::ws_ready));
            entered.wait("the worker's first item");
            script.send(0, Tag::ws_steal_request);
            requested.set();
            script.expect_result(Range{held, 1});
            const auto reply = wq::detail::StealReply::decode(
                script.expect(0, Mailbox::worker, tag_value(Tag::ws_steal_reply)).payload);
            if (last) {
                EXPECT_TRUE(reply.stolen.empty()) << "nothing was left to give";
            } else {
                EXPECT_EQ(reply.stolen, (Range{held + 1, 1}));
            }
            EXPECT_EQ(reply.kept, 0U);

            // Nothing left: after start it asks rank 0, which has nothing either, until terminate.
            script.send(0, Tag::ws_start);
            EXPECT_EQ(script.expect_request(), 0);
            script.end_with_request_unanswered(0);
            for (std::size_t item = 0; item < items; ++item) {
                EXPECT_EQ(script.computed(item), item == held ? 1 : 0) << "N=" << items << " item " << item;
            }
        });
    }
}

// ---- Whole runs. -----------------------------------------------------------------------------------

struct Outcome {
    std::vector<int> computed;  // how often each item ran
    bool results_in_place = true;
    wq::RunReport report;
};

// One work_stealing run (or `strategy`) of `items` items at `ranks` ranks; the body sleeps `body_sleep`
// per item if non-zero, so that a slowdown has something to multiply.
Outcome run(int ranks, std::size_t items, wq::Options options, std::chrono::microseconds body_sleep = 0us,
            const std::string& strategy = "work_stealing",
            const wq::testing::Heterogeneity& heterogeneity = {}) {
    options.strategy = strategy;
    options.reissue = false;  // each item computed once (see the note at the top)
    std::vector<std::atomic<int>> computed(items);
    Outcome outcome;
    wq::run_in_process(ranks, [&](wq::Transport& transport) {
        wq::RunReport report;
        auto values = wq::map(transport, items,
                              wq::testing::with_heterogeneity(
                                  [&](std::size_t item) {
                                      computed[item].fetch_add(1);
                                      if (body_sleep.count() > 0) {
                                          std::this_thread::sleep_for(body_sleep);
                                      }
                                      return std::uint64_t{item * 2654435761ULL};
                                  },
                                  heterogeneity, transport.rank()),
                              options, &report);
        if (transport.rank() != 0) {
            return;
        }
        for (std::size_t item = 0; item < items; ++item) {
            if (values[item] != item * 2654435761ULL) {
                outcome.results_in_place = false;
            }
        }
        outcome.report = std::move(report);
    });
    for (auto& count : computed) {
        outcome.computed.push_back(count.load());
    }
    return outcome;
}

void expect_exactly_once(const Outcome& outcome, int ranks, std::size_t items, const std::string& where) {
    for (std::size_t item = 0; item < items; ++item) {
        ASSERT_EQ(outcome.computed[item], 1) << where << " item " << item;
    }
    EXPECT_TRUE(outcome.results_in_place) << where;
    ASSERT_EQ(outcome.report.ranks.size(), static_cast<std::size_t>(ranks)) << where;
    std::size_t total = 0;
    for (const auto& r : outcome.report.ranks) {
        total += r.items;
    }
    EXPECT_EQ(total, items) << where;
}

// (a) Many seeded runs: random delays of 20-100 us per item, sometimes a slow rank, over the awkward
// item counts and 1..16 ranks.
TEST(WorkStealingRuns, every_item_exactly_once_over_many_seeded_runs) {
    const auto start = std::chrono::steady_clock::now();
    int runs = 0;
    for (std::uint64_t round = 0; round < static_cast<std::uint64_t>(wq::test::test_rounds(7)); ++round) {
        for (int ranks = 1; ranks <= 16; ++ranks) {
            const auto p = static_cast<std::size_t>(ranks);
            for (std::size_t items : {std::size_t{0}, std::size_t{1}, p - 1, p, std::size_t{1000}}) {
                const std::uint64_t seed = round * 1000 + p * 10 + (items % 7);
                wq::Options options;
                options.reissue = false;  // exactly-once computation and the strategy's own protocol: see the
                                          // note at the top
                options.seed = seed;
                wq::testing::Heterogeneity heterogeneity;
                heterogeneity.random_delay_s = 20e-6 * static_cast<double>(1 + seed % 5);
                heterogeneity.delay_seed = seed * 7919;
                auto body_sleep = 0us;
                if (ranks > 1 && seed % 3 == 0) {  // one slow rank, 2x to 8x
                    heterogeneity.slowdown.assign(p, 1.0);
                    heterogeneity.slowdown[seed % p] = static_cast<double>(2 + seed % 7);
                    body_sleep = 10us;
                }
                const std::string where = "P=" + std::to_string(ranks) + " N=" + std::to_string(items) +
                                          " seed=" + std::to_string(seed) + " " + heterogeneity.describe();
                Outcome outcome;
                within(60s, where, [&] {
                    outcome = run(ranks, items, options, body_sleep, "work_stealing", heterogeneity);
                });
                expect_exactly_once(outcome, ranks, items, where);
                if (HasFatalFailure()) {
                    return;
                }
                ++runs;
            }
        }
    }
    std::printf("%d runs in %.1f s\n", runs,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
}

// (b) Ranks that start with no work (N < P) steal, get nothing, and still end the run.
TEST(WorkStealingRuns, ranks_without_initial_work) {
    for (int ranks = 2; ranks <= 12; ++ranks) {
        for (std::size_t items = 0; items < static_cast<std::size_t>(ranks); ++items) {
            wq::Options options;
            options.reissue =
                false;  // exactly-once computation and the strategy's own protocol: see the note at the top
            options.seed = static_cast<std::uint64_t>(ranks);
            wq::testing::Heterogeneity delays;
            delays.random_delay_s = 50e-6;
            delays.delay_seed = items;
            const std::string where = "P=" + std::to_string(ranks) + " N=" + std::to_string(items);
            Outcome outcome;
            within(60s, where, [&] { outcome = run(ranks, items, options, 0us, "work_stealing", delays); });
            expect_exactly_once(outcome, ranks, items, where);
        }
    }
}

// (c) Finished ranks asked for work: one rank holds the only slow item for a while, the other two have
// finished theirs and ask each other and it, over and over, until terminate. Then the transport is
// reused for a second run, which fails if anything of the first was left in a mailbox.
TEST(WorkStealingRuns, finished_ranks_still_answer_and_leave_nothing_behind) {
    within(60s, "P=3 N=3", [] {
        std::vector<std::atomic<int>> computed(3);
        wq::run_in_process(3, [&](wq::Transport& transport) {
            wq::Options options;
            options.reissue =
                false;  // exactly-once computation and the strategy's own protocol: see the note at the top
            options.strategy = "work_stealing";
            wq::testing::Heterogeneity slow;
            slow.slowdown = {1.0, 1.0, 40.0};
            for (int repeat = 0; repeat < 3; ++repeat) {
                wq::for_each(transport, 3,
                             wq::testing::with_heterogeneity(
                                 [&](std::size_t item) {
                                     computed[item].fetch_add(1);
                                     std::this_thread::sleep_for(500us);
                                 },
                                 slow, transport.rank()),
                             options);
            }
        });
        for (auto& count : computed) {
            EXPECT_EQ(count.load(), 3);
        }
    });
}

// (d) A rank that runs dry takes work from a busy one, over a whole run: rank 0's last item (99) ends
// only once rank 1 has begun its first (100), and that one ends only once rank 0 has sent rank 1 a
// steal request. Rank 1 answers then with the back half of 101..199, i.e. 151..199, and rank 0
// computes at least the first of those before anyone can steal from it in turn. (How much more each
// rank computes then depends on time.)
TEST(WorkStealingRuns, a_rank_that_runs_dry_takes_work_from_a_busy_one) {
    within(60s, "P=2 N=200", [] {
        constexpr std::size_t kItems = 200;
        wq::test::Flag begun;  // rank 1 is in item 100: its unstarted items are 101..199
        wq::test::Flag asked;
        std::vector<std::atomic<int>> computed(kItems);
        wq::RunReport report;
        const auto observe = wq::test::set_when_sent(asked, 0, 1, tag_value(Tag::ws_steal_request));
        wq::test::run_in_process_observed(2, observe, [&](wq::Transport& transport) {
            wq::Options options;
            options.reissue =
                false;  // exactly-once computation and the strategy's own protocol: see the note at the top
            options.strategy = "work_stealing";
            options.trace = true;
            const wq::RunReport here = wq::for_each(
                transport, kItems,
                [&](std::size_t item) {
                    computed[item].fetch_add(1);
                    if (item == kItems / 2 - 1) {
                        begun.wait("rank 1's first item");
                    }
                    if (item == kItems / 2) {
                        begun.set();
                        asked.wait("rank 0's steal request");
                    }
                },
                options);
            if (transport.rank() == 0) {
                report = here;
            }
        });
        for (std::size_t item = 0; item < kItems; ++item) {
            ASSERT_EQ(computed[item].load(), 1) << "item " << item;
        }
        // Each rank stamps its events on its own clock: rank 0's first steal is first on rank 0's.
        const auto first_steal = std::find_if(report.events.begin(), report.events.end(), [](const auto& e) {
            return e.kind == wq::TraceKind::steal && e.rank == 0;
        });
        ASSERT_NE(first_steal, report.events.end()) << "rank 0 recorded no steal";
        EXPECT_EQ(first_steal->from, 1);
        EXPECT_EQ(first_steal->first, 151U);
        EXPECT_EQ(first_steal->count, 49U);
        ASSERT_EQ(report.ranks.size(), 2U);
        EXPECT_GT(report.ranks[0].items, 100U) << "rank 1 computed " << report.ranks[1].items;
    });
}

}  // namespace
