// Observability on the in-process transport: with Options::trace the chunk events cover every item
// exactly once for every strategy, and the Chrome trace written from them parses as JSON and says the
// same; the strategies' own events (requests and assignments, steals, reassignments) appear and are
// consistent; Options::record_costs gives one cost per item, measured per item also for range bodies;
// on_progress counts up to the total on rank 0, throttled; and with neither option nothing is recorded.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <wq/testing.hpp>
#include <wq/trace.hpp>
#include <wq/wq.hpp>

#include "core/messages.hpp"
#include "observed_transport.hpp"

// Options::reissue is off where these tests check what a run computes (each item once, on the rank
// the strategy or the retry chose) or the strategy's own messages: with it on, an idle rank may
// compute a copy of an item another rank holds, delivered once all the same (reissue_test.cpp).

namespace {

using namespace std::chrono_literals;

using wq::detail::Tag;
using wq::detail::tag_value;

struct Observed {
    wq::RunReport report;  // rank 0's
    double outer_s = 0.0;  // the test's clock around the whole run: every event and cost lies within
    std::vector<std::pair<std::size_t, std::size_t>> progress;  // on_progress's calls on rank 0
    std::size_t progress_elsewhere = 0;                         // its calls on other ranks (none)
};

// A forced order of events: `observe` sees every message once it is sent, `hook` runs before each
// item's body (to hold the item until `observe` has seen something).
struct Forcing {
    wq::test::SendObserver observe;
    std::function<void(std::size_t)> hook;
};

// Runs a map over `items` items at `ranks` in-process ranks with `options` (and a sleep of `wait`
// per item, so that a slowdown has something to act on), and returns what rank 0 saw.
Observed run_map(int ranks, std::size_t items, wq::Options options, std::chrono::microseconds wait = 0us,
                 const wq::testing::Heterogeneity& heterogeneity = {}, const Forcing& forcing = {}) {
    Observed run;
    std::mutex mutex;
    const auto observe = [&](const wq::test::SentMessage& message) {
        if (forcing.observe) {
            forcing.observe(message);
        }
    };
    const auto outer_start = std::chrono::steady_clock::now();
    wq::test::run_in_process_observed(ranks, observe, [&](wq::Transport& transport) {
        wq::Options mine = options;
        const int rank = transport.rank();
        mine.on_progress = [&, rank](std::size_t done, std::size_t total) {
            const std::lock_guard lock(mutex);
            if (rank == 0) {
                run.progress.emplace_back(done, total);
            } else {
                ++run.progress_elsewhere;
            }
        };
        wq::RunReport report;
        (void)wq::map(transport, items,
                      wq::testing::with_heterogeneity(
                          [&](std::size_t item) {
                              if (forcing.hook) {
                                  forcing.hook(item);
                              }
                              if (wait > 0us)
                                  std::this_thread::sleep_for(wait);
                              return item;
                          },
                          heterogeneity, rank),
                      mine, &report);
        if (rank == 0)
            run.report = std::move(report);
    });
    run.outer_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - outer_start).count();
    return run;
}

std::string where(const std::string& strategy, int ranks, std::size_t items) {
    return strategy + " P=" + std::to_string(ranks) + " N=" + std::to_string(items);
}

// The chunk events cover 0..items-1 exactly once, each on the rank the statistics say, stamped from
// the run's start (no event before it) and ending within the time the test saw the whole run take
// (`outer_s`: every rank's clock starts after the test's and every event ends before the test's
// clock stops, on any machine however loaded).
void expect_chunks_cover(const wq::RunReport& report, std::size_t items, double outer_s,
                         const std::string& what) {
    std::vector<int> covered(items, 0);
    std::vector<std::size_t> per_rank(report.ranks.size(), 0);
    std::int64_t previous_ns = 0;
    const auto outer_ns = static_cast<std::int64_t>(outer_s * 1e9) + 1;
    for (const wq::TraceEvent& e : report.events) {
        ASSERT_GE(e.start_ns, previous_ns) << what << ": events are ordered by start";
        previous_ns = e.start_ns;
        ASSERT_GE(e.start_ns, 0) << what;
        ASSERT_LE(e.start_ns + e.duration_ns, outer_ns) << what;
        ASSERT_GE(e.rank, 0) << what;
        ASSERT_LT(static_cast<std::size_t>(e.rank), report.ranks.size()) << what;
        if (e.kind != wq::TraceKind::chunk)
            continue;
        ASSERT_EQ(e.thread, 0) << what << ": chunks are computed by the worker";
        ASSERT_GE(e.duration_ns, 0) << what;
        ASSERT_LE(e.first + e.count, items) << what;
        for (std::uint64_t item = e.first; item < e.first + e.count; ++item)
            ++covered[item];
        per_rank[static_cast<std::size_t>(e.rank)] += e.count;
    }
    for (std::size_t item = 0; item < items; ++item)
        ASSERT_EQ(covered[item], 1) << what << " item " << item;
    for (std::size_t r = 0; r < report.ranks.size(); ++r)
        EXPECT_EQ(per_rank[r], report.ranks[r].items) << what;
}

// The same, read back from the Chrome trace file.
void expect_trace_file_covers(const wq::RunReport& report, std::size_t items, const std::string& what) {
    std::ostringstream out;
    wq::write_chrome_trace(out, report);
    const nlohmann::json trace = nlohmann::json::parse(out.str());  // throws if it is not JSON
    ASSERT_TRUE(trace["traceEvents"].is_array()) << what;
    std::vector<int> covered(items, 0);
    std::size_t instants = 0;
    for (const auto& event : trace["traceEvents"]) {
        const std::string ph = event.at("ph");
        ASSERT_TRUE(event.at("pid").is_number_integer()) << what;
        ASSERT_TRUE(event.at("tid").is_number_integer()) << what;
        if (ph == "M")
            continue;
        ASSERT_TRUE(event.at("ts").is_number()) << what;
        if (ph == "i") {
            ++instants;
            continue;
        }
        ASSERT_EQ(ph, "X") << what;
        ASSERT_EQ(event.at("name"), "chunk") << what;
        ASSERT_GE(event.at("dur").get<double>(), 0.0) << what;
        const auto first = event.at("args").at("first").get<std::size_t>();
        const auto count = event.at("args").at("count").get<std::size_t>();
        ASSERT_LE(first + count, items) << what;
        for (std::size_t item = first; item < first + count; ++item)
            ++covered[item];
    }
    for (std::size_t item = 0; item < items; ++item)
        ASSERT_EQ(covered[item], 1) << what << " item " << item;
    const auto chunks =
        static_cast<std::size_t>(std::count_if(report.events.begin(), report.events.end(),
                                               [](const auto& e) { return e.kind == wq::TraceKind::chunk; }));
    EXPECT_EQ(instants, report.events.size() - chunks) << what;
}

TEST(TraceTest, chunk_events_cover_every_item_exactly_once_for_every_strategy) {
    for (const std::string& strategy : wq::strategy_names()) {
        for (int ranks : {1, 2, 3, 4}) {
            for (std::size_t items : {std::size_t{0}, std::size_t{1}, std::size_t{7}, std::size_t{150}}) {
                wq::Options options;
                options.reissue = false;  // exactly-once computation and the strategy's own protocol: see the note at the top
                options.strategy = strategy;
                options.trace = true;
                wq::testing::Heterogeneity delays;
                delays.random_delay_s = 20e-6;
                const Observed run = run_map(ranks, items, options, 0us, delays);
                const std::string what = where(strategy, ranks, items);
                expect_chunks_cover(run.report, items, run.outer_s, what);
                expect_trace_file_covers(run.report, items, what);
            }
        }
    }
}

TEST(TraceTest, master_worker_records_each_request_and_each_assignment) {
    wq::Options options;
    options.reissue = false;  // exactly-once computation and the strategy's own protocol: see the note at the top
    options.trace = true;
    options.chunk = "gss";
    options.prefetch = 2;
    const std::size_t items = 300;
    const Observed run = run_map(3, items, options, 20us);
    std::vector<int> assigned(items, 0);
    std::vector<std::size_t> requests(3, 0);
    std::vector<std::size_t> chunks(3, 0);
    for (const wq::TraceEvent& e : run.report.events) {
        switch (e.kind) {
            case wq::TraceKind::assign:
                EXPECT_EQ(e.rank, 0);
                EXPECT_EQ(e.thread, wq::coordinator_thread) << "the master is rank 0's coordinator";
                for (std::uint64_t item = e.first; item < e.first + e.count; ++item)
                    ++assigned[item];
                break;
            case wq::TraceKind::request:
                EXPECT_EQ(e.thread, 0);
                EXPECT_EQ(e.from, e.rank);
                ++requests[static_cast<std::size_t>(e.rank)];
                break;
            case wq::TraceKind::chunk:
                ++chunks[static_cast<std::size_t>(e.rank)];
                break;
            default:
                ADD_FAILURE() << "master_worker recorded a " << wq::trace_kind_name(e.kind);
        }
    }
    for (std::size_t item = 0; item < items; ++item)
        ASSERT_EQ(assigned[item], 1) << "item " << item;
    // Every chunk was asked for, and every request but the last few (answered "no more") got one.
    for (std::size_t r = 0; r < 3; ++r) {
        EXPECT_GE(requests[r], chunks[r]) << "rank " << r;
        EXPECT_LE(requests[r], chunks[r] + 3) << "rank " << r;
    }
}

// Rank 0's last item of its block (99) is held until rank 1 has begun its first (100), and that one
// until rank 0 has sent rank 1 a message with `tag`: for work_stealing, rank 0's first steal request,
// answered with the back half of what rank 1 has not started, 151..199.
Forcing hold_rank1_until(int tag) {
    auto begun = std::make_shared<wq::test::Flag>();
    auto sent = std::make_shared<wq::test::Flag>();
    // The observer refers to *sent, which the hook's copy of `sent` keeps alive with the Forcing.
    return Forcing{wq::test::set_when_sent(*sent, 0, 1, tag), [begun, sent](std::size_t item) {
                       if (item == 99) {
                           begun->wait("rank 1's first item");
                       }
                       if (item == 100) {
                           begun->set();
                           sent->wait("the message to rank 1 that item 100 waits for");
                       }
                   }};
}

TEST(TraceTest, work_stealing_records_who_stole_what_from_whom) {
    wq::Options options;
    options.reissue = false;  // exactly-once computation and the strategy's own protocol: see the note at the top
    options.strategy = "work_stealing";
    options.trace = true;
    const std::size_t items = 200;
    const Observed run =
        run_map(2, items, options, 0us, {}, hold_rank1_until(tag_value(Tag::ws_steal_request)));
    std::size_t steals = 0;
    const wq::TraceEvent* first_of_rank0 = nullptr;
    for (const wq::TraceEvent& e : run.report.events) {
        if (e.kind != wq::TraceKind::steal)
            continue;
        ++steals;
        EXPECT_EQ(e.rank, e.to) << "the thief records the steal";
        EXPECT_NE(e.from, e.to);
        EXPECT_GT(e.count, 0u);
        EXPECT_LE(e.first + e.count, items);
        if (e.rank == 0 && first_of_rank0 == nullptr) {
            first_of_rank0 = &e;  // events of one rank are in the order of its own clock
        }
    }
    EXPECT_GE(steals, 1u);
    ASSERT_NE(first_of_rank0, nullptr);
    EXPECT_EQ(first_of_rank0->from, 1);
    EXPECT_EQ(first_of_rank0->first, 151u);
    EXPECT_EQ(first_of_rank0->count, 49u) << "thieves take the back half";
}

// Rank 1's first item is held until the coordinator has asked rank 1 to release items (it will: rank
// 1 reports nothing, and once rank 0 runs dry only rank 1 has items to spare). What rank 1 releases is
// recorded as reassignments by rank 0's coordinator; it cannot contain item 100, which had started.
TEST(TraceTest, adaptive_records_each_reassignment) {
    wq::Options options;
    options.reissue = false;  // exactly-once computation and the strategy's own protocol: see the note at the top
    options.strategy = "adaptive";
    options.trace = true;
    const std::size_t items = 200;
    const Observed run = run_map(2, items, options, 0us, {}, hold_rank1_until(tag_value(Tag::ad_release)));
    std::size_t from_rank1 = 0;
    for (const wq::TraceEvent& e : run.report.events) {
        if (e.kind != wq::TraceKind::reassign)
            continue;
        EXPECT_EQ(e.rank, 0);
        EXPECT_EQ(e.thread, wq::coordinator_thread) << "the rebalancer is rank 0's coordinator";
        // (from == to happens: water-filling may pour some released items back onto their source.)
        EXPECT_GE(e.from, 0);
        EXPECT_GE(e.to, 0);
        EXPECT_GT(e.count, 0u);
        EXPECT_LE(e.first + e.count, items);
        if (e.from == 1) {
            from_rank1 += e.count;
            EXPECT_FALSE(e.first <= 100 && 100 < e.first + e.count) << "item 100 had started";
        }
    }
    EXPECT_GE(from_rank1, 1u) << "rank 1 was asked while it held 99 unstarted items";
    // The chunk events still cover every item once, wherever it went.
    expect_chunks_cover(run.report, items, run.outer_s, "adaptive with reassignments");
}

TEST(TraceTest, records_nothing_unless_asked) {
    for (const std::string& strategy : wq::strategy_names()) {
        wq::Options options;
        options.reissue = false;  // exactly-once computation and the strategy's own protocol: see the note at the top
        options.strategy = strategy;
        const Observed run = run_map(3, 50, options);
        EXPECT_TRUE(run.report.events.empty()) << strategy;
        EXPECT_TRUE(run.report.costs.empty()) << strategy;
    }
}

TEST(TraceTest, the_trace_file_of_no_events_is_json_too) {
    wq::RunReport report;
    std::ostringstream out;
    wq::write_chrome_trace(out, report);
    EXPECT_TRUE(nlohmann::json::parse(out.str())["traceEvents"].empty());
}

// --- Costs ---------------------------------------------------------------------------------------

TEST(CostsTest, one_cost_per_item_on_the_rank_that_computed_it) {
    for (const std::string& strategy : wq::strategy_names()) {
        for (int ranks : {1, 3}) {
            const std::size_t items = 60;
            wq::Options options;
            options.reissue = false;  // exactly-once computation and the strategy's own protocol: see the note at the top
            options.strategy = strategy;
            options.record_costs = true;
            options.trace = true;
            const Observed run = run_map(ranks, items, options, 200us);
            const std::string what = where(strategy, ranks, items);
            ASSERT_EQ(run.report.costs.size(), items) << what;
            // The rank of each item's cost is the rank whose chunk holds the item.
            std::vector<int> computed_by(items, -1);
            for (const auto& e : run.report.events) {
                if (e.kind != wq::TraceKind::chunk)
                    continue;
                for (std::uint64_t item = e.first; item < e.first + e.count; ++item)
                    computed_by[item] = e.rank;
            }
            for (std::size_t item = 0; item < items; ++item) {
                EXPECT_EQ(run.report.costs[item].rank, computed_by[item]) << what << " item " << item;
                // At least the body's sleep (sleep_for never returns early), at most the whole run.
                EXPECT_GE(run.report.costs[item].seconds, 200e-6) << what << " item " << item;
                EXPECT_LE(run.report.costs[item].seconds, run.outer_s) << what << " item " << item;
            }
        }
    }
}

// A slowdown is part of the body (wq::testing wraps it), so an item's cost includes it.
TEST(CostsTest, include_what_a_body_wrapper_adds) {
    wq::Options options;
    options.reissue = false;  // exactly-once computation and the strategy's own protocol: see the note at the top
    options.strategy = "static_block";
    options.record_costs = true;
    wq::testing::Heterogeneity slow;
    slow.slowdown = {1.0, 20.0};
    const Observed run = run_map(2, 10, options, 1000us, slow);
    ASSERT_EQ(run.report.costs.size(), 10u);
    for (std::size_t item = 5; item < 10; ++item) {
        EXPECT_EQ(run.report.costs[item].rank, 1);
        EXPECT_GE(run.report.costs[item].seconds, 20e-3) << "the body's 1 ms, slowed down 20 times";
    }
}

// A range body: called per item when the costs are recorded, per chunk otherwise.
std::vector<std::size_t> range_counts(bool record_costs, wq::RunReport& report) {
    std::vector<std::size_t> counts;
    std::mutex mutex;
    wq::run_in_process(2, [&](wq::Transport& transport) {
        wq::Options options;
        options.reissue = false;  // exactly-once computation and the strategy's own protocol: see the note at the top
        options.chunk = "fixed:8";
        options.prefetch = 0;  // every chunk 8 items (prefetch requests would get single items)
        options.record_costs = record_costs;
        wq::RunReport local;
        const auto values = wq::map(
            transport, 64,
            [&](wq::Range range) {
                {
                    const std::lock_guard lock(mutex);
                    counts.push_back(range.count);
                }
                std::this_thread::sleep_for(std::chrono::microseconds(100 * range.count));
                std::vector<std::size_t> out(range.count);
                for (std::size_t k = 0; k < range.count; ++k)
                    out[k] = range.first + k;
                return out;
            },
            options, &local);
        if (transport.rank() == 0) {
            for (std::size_t item = 0; item < 64; ++item)
                EXPECT_EQ(values[item], item);
            report = std::move(local);
        }
    });
    return counts;
}

TEST(CostsTest, a_range_body_is_called_per_item_only_when_costs_are_recorded) {
    wq::RunReport report;
    const auto per_chunk = range_counts(false, report);
    EXPECT_EQ(per_chunk.size(), 8u);
    EXPECT_TRUE(std::all_of(per_chunk.begin(), per_chunk.end(), [](std::size_t c) { return c == 8; }));
    EXPECT_TRUE(report.costs.empty());

    const auto per_item = range_counts(true, report);
    EXPECT_EQ(per_item.size(), 64u);
    EXPECT_TRUE(std::all_of(per_item.begin(), per_item.end(), [](std::size_t c) { return c == 1; }));
    ASSERT_EQ(report.costs.size(), 64u);
    for (const wq::ItemCost& cost : report.costs) {
        EXPECT_GE(cost.rank, 0);
        EXPECT_GE(cost.seconds, 100e-6);
    }
}

// --- Progress ------------------------------------------------------------------------------------

TEST(ProgressTest, counts_up_to_the_total_on_rank_0_only) {
    for (const std::string& strategy : wq::strategy_names()) {
        wq::Options options;
        options.reissue = false;  // exactly-once computation and the strategy's own protocol: see the note at the top
        options.strategy = strategy;
        options.progress_interval_s = 0.0;
        const std::size_t items = 40;
        const Observed run = run_map(3, items, options);
        ASSERT_FALSE(run.progress.empty()) << strategy;
        EXPECT_EQ(run.progress_elsewhere, 0u) << strategy;
        for (std::size_t i = 0; i < run.progress.size(); ++i) {
            EXPECT_EQ(run.progress[i].second, items) << strategy;
            if (i > 0) {
                EXPECT_GT(run.progress[i].first, run.progress[i - 1].first) << strategy;
            }
        }
        EXPECT_EQ(run.progress.back().first, items) << strategy;
    }
}

TEST(ProgressTest, is_throttled_but_always_reports_the_end) {
    wq::Options options;
    options.reissue = false;  // exactly-once computation and the strategy's own protocol: see the note at the top
    options.strategy = "static_cyclic";
    options.progress_interval_s = 3600.0;
    const std::size_t items = 200;
    const Observed run = run_map(2, items, options, 50us);
    ASSERT_EQ(run.progress.size(), 2u) << "the first result, then only the last";
    EXPECT_EQ(run.progress.back(), std::make_pair(items, items));
}

}  // namespace
