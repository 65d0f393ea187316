// Retries of failing items (Options::retries) on the in-process transport: a body whose first call
// fails (on one rank only) is computed again on another rank and the run succeeds with every
// result, for every strategy at 1-4 ranks; the report names the retried item; the items of the
// failed chunk after the failure go with it and nothing computed before it is computed again; a
// body that always fails ends the run after its retries, naming the item; for_each and range bodies.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <wq/wq.hpp>

// Options::reissue is off where these tests check what a run computes (each item once, on the rank
// the strategy or the retry chose) or the strategy's own messages: with it on, an idle rank may
// compute a copy of an item another rank holds, delivered once all the same (reissue_test.cpp).

namespace {

constexpr std::size_t kItems = 200;

double value_of(std::size_t item) { return 0.5 * static_cast<double>(item) + 1.0; }

// What happened to each item: how often its body ran, succeeded, and on which ranks it succeeded.
struct Ledger {
    std::mutex mutex;
    std::vector<int> calls = std::vector<int>(kItems, 0);
    std::vector<int> successes = std::vector<int>(kItems, 0);
    std::vector<int> succeeded_on = std::vector<int>(kItems, -1);
    std::map<int, int> calls_on_rank;

    // Records a call of item on rank; true if it is the rank's first call.
    bool call(std::size_t item, int rank) {
        const std::lock_guard lock(mutex);
        ++calls[item];
        return calls_on_rank[rank]++ == 0;
    }
    void success(std::size_t item, int rank) {
        const std::lock_guard lock(mutex);
        ++successes[item];
        succeeded_on[item] = rank;
    }
};

struct Outcome {
    std::vector<double> values;
    wq::RunReport report;
    std::vector<std::string> remote_errors;
    int aborted = 0;
};

// Maps over kItems at `ranks` ranks; `fails(item, rank, first_call_on_rank)` says whether the body throws.
template <class Fails>
Outcome run_with(int ranks, const wq::Options& options, Ledger& ledger, Fails&& fails) {
    Outcome out;
    std::mutex mutex;
    wq::run_in_process(ranks, [&](wq::Transport& transport) {
        const int rank = transport.rank();
        try {
            wq::RunReport report;
            auto values = wq::map(
                transport, kItems,
                [&](std::size_t item) {
                    const bool first = ledger.call(item, rank);
                    if (fails(item, rank, first))
                        throw std::runtime_error("planted failure of item " + std::to_string(item) +
                                                 " on rank " + std::to_string(rank));
                    ledger.success(item, rank);
                    return value_of(item);
                },
                options, &report);
            if (rank == 0) {
                out.values = std::move(values);
                out.report = std::move(report);
            }
        } catch (const wq::RemoteError& e) {
            const std::lock_guard lock(mutex);
            out.remote_errors.emplace_back(e.what());
        } catch (const wq::AbortedError&) {
            const std::lock_guard lock(mutex);
            ++out.aborted;
        }
    });
    return out;
}

std::vector<double> expected_values() {
    std::vector<double> v(kItems);
    for (std::size_t i = 0; i < kItems; ++i)
        v[i] = value_of(i);
    return v;
}

class RetryStrategy : public ::testing::TestWithParam<std::string> {};

TEST_P(RetryStrategy,
       a_body_that_fails_the_first_time_on_one_rank_is_retried_elsewhere_and_the_run_succeeds) {
    for (int ranks = 1; ranks <= 4; ++ranks) {
        const std::string where = GetParam() + " P=" + std::to_string(ranks);
        // The run's very first call of the body fails, on whichever rank makes it (a rank chosen in
        // advance might get no item at all); every other call succeeds.
        std::atomic<int> flaky{-1};
        Ledger ledger;
        wq::Options options;
        options.reissue = false;  // exactly-once computation and the strategy's own protocol: see the note at the top
        options.strategy = GetParam();
        options.retries = 1;
        const Outcome o = run_with(ranks, options, ledger, [&](std::size_t, int rank, bool) {
            int none = -1;
            return flaky.compare_exchange_strong(none, rank);
        });
        ASSERT_TRUE(o.remote_errors.empty()) << where << ": " << o.remote_errors.front();
        EXPECT_EQ(o.values, expected_values()) << where;
        ASSERT_EQ(o.report.retries.size(), 1U) << where;
        const wq::RetriedItem& retried = o.report.retries.front();
        EXPECT_EQ(retried.rank, flaky.load()) << where;
        EXPECT_NE(retried.error.find("planted failure of item " + std::to_string(retried.item)),
                  std::string::npos)
            << retried.error;
        EXPECT_EQ(ledger.calls[retried.item], 2) << where << ": the failed item ran twice";
        if (ranks > 1) {
            EXPECT_NE(ledger.succeeded_on[retried.item], flaky.load())
                << where << ": retried on another rank";
        }
        for (std::size_t i = 0; i < kItems; ++i)
            ASSERT_EQ(ledger.successes[i], 1) << where << ": item " << i << " must be computed once";
    }
}

TEST_P(RetryStrategy, a_body_that_always_fails_ends_the_run_after_its_retries_naming_the_item) {
    for (int ranks : {1, 3}) {
        Ledger ledger;
        wq::Options options;
        options.reissue = false;  // exactly-once computation and the strategy's own protocol: see the note at the top
        options.strategy = GetParam();
        options.retries = 2;
        const Outcome o =
            run_with(ranks, options, ledger, [](std::size_t item, int, bool) { return item == 37; });
        const std::string where = GetParam() + " P=" + std::to_string(ranks);
        ASSERT_EQ(o.remote_errors.size(), 1U) << where;
        EXPECT_EQ(o.aborted, ranks - 1) << where;
        EXPECT_NE(o.remote_errors[0].find("planted failure of item 37"), std::string::npos)
            << o.remote_errors[0];
        EXPECT_NE(o.remote_errors[0].find("item 37, after 2 retries"), std::string::npos)
            << o.remote_errors[0];
        EXPECT_EQ(ledger.calls[37], 3) << where << ": the first attempt and two retries";
    }
}

INSTANTIATE_TEST_SUITE_P(AllStrategies, RetryStrategy, ::testing::ValuesIn(wq::strategy_names()));

TEST(RetryTest, the_rest_of_a_failed_chunk_goes_with_the_retry_and_nothing_before_it_is_computed_again) {
    Ledger ledger;
    wq::Options options;
    options.reissue = false;  // exactly-once computation and the strategy's own protocol: see the note at the top
    options.strategy = "master_worker";
    options.chunk = "fixed:50";
    options.retries = 1;
    // The first call of item 10 fails, wherever it is: items 0..9 of its chunk are in by then.
    std::atomic<bool> failed{false};
    const Outcome o = run_with(3, options, ledger, [&](std::size_t item, int, bool) {
        return item == 10 && !failed.exchange(true);
    });
    ASSERT_TRUE(o.remote_errors.empty()) << o.remote_errors.front();
    EXPECT_EQ(o.values, expected_values());
    for (std::size_t i = 0; i < kItems; ++i) {
        EXPECT_EQ(ledger.successes[i], 1) << "item " << i;
        EXPECT_EQ(ledger.calls[i], i == 10 ? 2 : 1) << "item " << i;
    }
    // Items 11..49 were never started by the failing rank: the rank that retried item 10 has them.
    const int retrier = ledger.succeeded_on[10];
    for (std::size_t i = 11; i < 50; ++i)
        EXPECT_EQ(ledger.succeeded_on[i], retrier) << "item " << i;
}

TEST(RetryTest, for_each_and_range_bodies_are_retried_without_repeating_what_succeeded) {
    for (const char* strategy : {"static_block", "work_stealing", "master_worker"}) {
        std::vector<std::atomic<int>> done(kItems);
        std::vector<std::atomic<bool>> failed_once(kItems);  // items 7, 57, 107, 157 fail once each
        wq::Options options;
        options.reissue = false;  // exactly-once computation and the strategy's own protocol: see the note at the top
        options.strategy = strategy;
        options.retries = 1;
        wq::run_in_process(3, [&](wq::Transport& transport) {
            (void)wq::for_each(
                transport, kItems,
                [&](std::size_t item) {
                    if (item % 50 == 7 && !failed_once[item].exchange(true))
                        throw std::runtime_error("flaky");
                    ++done[item];
                },
                options);
        });
        for (std::size_t i = 0; i < kItems; ++i)
            EXPECT_EQ(done[i].load(), 1) << strategy << " item " << i;

        // A range body: its failing call is retried as a whole, the calls before it are kept.
        std::vector<std::atomic<int>> computed(kItems);
        std::atomic<bool> thrown{false};
        std::vector<double> values;
        wq::RunReport report;
        wq::run_in_process(2, [&](wq::Transport& transport) {
            wq::RunReport mine;
            auto v = wq::map(
                transport, kItems,
                [&](wq::Range range) {
                    if (range.first <= 120 && 120 < range.end() && !thrown.exchange(true))
                        throw std::runtime_error("range failure");
                    std::vector<double> out;
                    for (std::size_t i = range.first; i < range.end(); ++i) {
                        ++computed[i];
                        out.push_back(value_of(i));
                    }
                    return out;
                },
                options, &mine);
            if (transport.rank() == 0) {
                values = std::move(v);
                report = std::move(mine);
            }
        });
        EXPECT_EQ(values, expected_values()) << strategy;
        for (std::size_t i = 0; i < kItems; ++i)
            EXPECT_EQ(computed[i].load(), 1) << strategy << " item " << i;
        ASSERT_EQ(report.retries.size(), 1U) << strategy;
        EXPECT_EQ(report.retries[0].error, "range failure");
    }
}

TEST(RetryTest, an_abort_while_retries_are_out_leaves_no_message_behind_for_the_next_run) {
    // Item 5 always fails; items 60 and 130 fail once, so their retries are out (or being computed)
    // when item 5's last retry fails and the run is aborted. A second run on the same transports must
    // then work: every retry was answered before the first run ended.
    for (const char* strategy : {"static_block", "static_cyclic", "adaptive"}) {
        for (int attempt = 0; attempt < 5; ++attempt) {
            std::vector<std::atomic<bool>> failed_once(kItems);
            std::atomic<int> remote{0};
            std::atomic<int> aborted{0};
            std::atomic<int> second_right{0};
            wq::run_in_process(3, [&](wq::Transport& transport) {
                wq::Options options;
                options.reissue = false;  // exactly-once computation and the strategy's own protocol: see the note at the top
                options.strategy = strategy;
                options.retries = 1;
                try {
                    (void)wq::map(
                        transport, kItems,
                        [&](std::size_t item) {
                            if (item == 5 ||
                                ((item == 60 || item == 130) && !failed_once[item].exchange(true)))
                                throw std::runtime_error("planted");
                            std::this_thread::sleep_for(std::chrono::microseconds(200));
                            return value_of(item);
                        },
                        options);
                } catch (const wq::RemoteError&) {
                    ++remote;
                } catch (const wq::AbortedError&) {
                    ++aborted;
                }
                const auto values = wq::map(transport, kItems, value_of, options);
                if (transport.rank() != 0 || values == expected_values())
                    ++second_right;
            });
            EXPECT_EQ(remote.load(), 1) << strategy;
            EXPECT_EQ(aborted.load(), 2) << strategy;
            EXPECT_EQ(second_right.load(), 3) << strategy << ": the next run on the same transports";
        }
    }
}

TEST(RetryTest, a_bad_retry_count_is_a_config_error_on_every_rank) {
    std::atomic<int> errors{0};
    wq::run_in_process(2, [&](wq::Transport& transport) {
        wq::Options options;
        options.reissue = false;  // exactly-once computation and the strategy's own protocol: see the note at the top
        options.retries = transport.rank() == 0 ? -1 : 0;
        try {
            (void)wq::map(transport, 10, value_of, options);
        } catch (const wq::ConfigError&) {
            ++errors;
        }
    });
    EXPECT_EQ(errors.load(), 2);
}

}  // namespace
