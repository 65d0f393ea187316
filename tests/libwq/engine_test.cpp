// The engine's promises beyond exactly-once (inprocess_strategy_test.cpp): where the coordinator may
// run, results in bounded pieces, one message per chunk for master_worker, strategies and chunk
// policies as objects, and the options' checks.

#include <algorithm>
#include <atomic>
#include <latch>
#include <mutex>
#include <numeric>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include <wq/wq.hpp>

namespace {

// Runs `rank_main` on `ranks` in-process ranks and collects what each threw as text ("" if nothing).
template <class RankMain>
std::vector<std::string> errors_of(int ranks, RankMain&& rank_main, bool threads = true) {
    std::vector<std::string> errors(static_cast<std::size_t>(ranks));
    wq::run_in_process(
        ranks,
        [&](wq::Transport& transport) {
            try {
                rank_main(transport);
            } catch (const wq::ConfigError& e) {
                errors[static_cast<std::size_t>(transport.rank())] = std::string("ConfigError: ") + e.what();
            }
        },
        threads);
    return errors;
}

TEST(CoordinatorMode, thread_without_thread_support_is_a_config_error_on_every_rank) {
    const auto errors = errors_of(
        3,
        [](wq::Transport& transport) {
            wq::Options options;
            options.coordinator = wq::CoordinatorMode::thread;
            wq::for_each(
                transport, 10, [](std::size_t) {}, options);
        },
        /*threads=*/false);
    for (const auto& error : errors)
        EXPECT_NE(error.find("ConfigError: coordinator mode 'thread' needs"), std::string::npos) << error;
}

TEST(CoordinatorMode, dedicated_needs_two_ranks) {
    const auto errors = errors_of(1, [](wq::Transport& transport) {
        wq::Options options;
        options.coordinator = wq::CoordinatorMode::dedicated;
        wq::for_each(
            transport, 10, [](std::size_t) {}, options);
    });
    EXPECT_NE(errors[0].find("needs at least 2 ranks"), std::string::npos) << errors[0];
}

TEST(CoordinatorMode, mismatched_modes_are_a_config_error_on_every_rank) {
    const auto errors = errors_of(3, [](wq::Transport& transport) {
        wq::Options options;
        options.coordinator =
            transport.rank() == 1 ? wq::CoordinatorMode::dedicated : wq::CoordinatorMode::automatic;
        wq::for_each(
            transport, 10, [](std::size_t) {}, options);
    });
    for (const auto& error : errors)
        EXPECT_NE(error.find("coordinator 'auto' but rank 1 has 'dedicated'"), std::string::npos) << error;
}

TEST(CoordinatorMode, names_round_trip_and_unknown_names_are_rejected) {
    for (auto mode : {wq::CoordinatorMode::automatic, wq::CoordinatorMode::thread,
                      wq::CoordinatorMode::inline_, wq::CoordinatorMode::dedicated}) {
        EXPECT_EQ(wq::parse_coordinator_mode(wq::coordinator_mode_name(mode)), mode);
    }
    EXPECT_THROW((void)wq::parse_coordinator_mode("threads"), wq::ConfigError);
}

TEST(InProcessTransport, a_one_thread_transport_refuses_a_second_thread) {
    wq::InProcessWorld world(1, /*threads=*/false);
    wq::InProcessTransport transport(world, 0);
    EXPECT_FALSE(transport.supports_threads());
    transport.send(0, wq::Mailbox::worker, 100, {});
    bool refused = false;
    std::thread other([&] {
        try {
            (void)transport.try_receive(wq::Mailbox::worker);
        } catch (const wq::ProtocolError&) {
            refused = true;
        }
    });
    other.join();
    EXPECT_TRUE(refused);
    EXPECT_TRUE(transport.try_receive(wq::Mailbox::worker).has_value()) << "the first thread still may";
}

// What a run of `items` items of `bytes_per_item`-byte results did, in pieces of at most `max_bytes`.
struct PieceRun {
    std::vector<wq::RankStats> ranks;
    bool results_right = true;
    std::size_t largest_call = 0;  // the most items one call of a range body got
};

template <class MakeResult>
PieceRun run_in_pieces(const std::string& strategy, const std::string& chunk, std::size_t items,
                       std::size_t max_bytes, bool range_body, MakeResult make_result) {
    PieceRun run;
    std::mutex mutex;
    wq::run_in_process(2, [&](wq::Transport& transport) {
        wq::Options options;
        options.reissue = false;  // the bytes are counted: copies (Options::reissue) would send some twice
        options.strategy = strategy;
        options.chunk = chunk;
        options.max_message_bytes = max_bytes;
        wq::RunReport report;
        using R = decltype(make_result(std::size_t{0}));
        std::vector<R> results;
        if (range_body) {
            results = wq::map(
                transport, items,
                [&](wq::Range range) {
                    {
                        std::lock_guard lock(mutex);
                        run.largest_call = std::max(run.largest_call, range.count);
                    }
                    std::vector<R> out;
                    for (std::size_t i = range.first; i < range.end(); ++i)
                        out.push_back(make_result(i));
                    return out;
                },
                options, &report);
        } else {
            results = wq::map(transport, items, make_result, options, &report);
        }
        if (transport.rank() == 0) {
            for (std::size_t i = 0; i < items; ++i)
                run.results_right = run.results_right && results[i] == make_result(i);
            run.ranks = report.ranks;
        }
    });
    return run;
}

// A result message is the piece's bytes plus 24 bytes of header and the note (24 bytes at most).
constexpr std::size_t kPieceOverhead = 48;

TEST(Pieces, item_results_stream_in_pieces_bounded_by_max_message_bytes) {
    // 100 chars: 108 bytes encoded; 1024-byte pieces hold 10 of them (the tenth crosses the bound).
    const auto row = [](std::size_t i) {
        return std::vector<char>(100, static_cast<char>('a' + i % 26));
    };
    for (const char* strategy : {"master_worker", "static_block", "work_stealing"}) {
        const PieceRun run = run_in_pieces(strategy, "fixed:50", 300, 1024, false, row);
        EXPECT_TRUE(run.results_right) << strategy;
        std::uint64_t bytes = 0;
        for (const auto& rank : run.ranks) {
            EXPECT_LE(rank.largest_message_bytes, 1024 + 108 + kPieceOverhead)
                << strategy << " rank " << rank.rank;
            bytes += rank.result_bytes;
        }
        EXPECT_EQ(bytes, 300U * 108U) << strategy;
    }
}

TEST(Pieces, a_range_body_is_called_on_sub_ranges_that_fit) {
    // 99 doubles: 8 + 792 = 800 bytes a row; 8192-byte pieces hold 10 rows.
    const auto row = [](std::size_t i) {
        return std::vector<double>(99, static_cast<double>(i));
    };
    const PieceRun run = run_in_pieces("master_worker", "fixed:64", 256, 8192, true, row);
    EXPECT_TRUE(run.results_right);
    EXPECT_LE(run.largest_call, 10U);
    EXPECT_GE(run.largest_call, 2U) << "after the first row, calls should take as many rows as fit";
    for (const auto& rank : run.ranks)
        EXPECT_LE(rank.largest_message_bytes, 8192 + kPieceOverhead) << "rank " << rank.rank;
}

TEST(Pieces, a_range_body_of_trivial_results_needs_no_first_guess) {
    // Raw doubles: 8 bytes each, known up front: 1024-byte pieces of 128 items from the first call.
    const PieceRun run = run_in_pieces("master_worker", "fixed:300", 1000, 1024, true,
                                       [](std::size_t i) { return static_cast<double>(i); });
    EXPECT_TRUE(run.results_right);
    EXPECT_EQ(run.largest_call, 128U);
}

TEST(Pieces, an_item_larger_than_the_bound_travels_alone) {
    const auto big = [](std::size_t i) {
        return std::vector<char>(5000, static_cast<char>(i));
    };
    const PieceRun run = run_in_pieces("master_worker", "fixed:7", 30, 1024, false, big);
    EXPECT_TRUE(run.results_right);
    for (const auto& rank : run.ranks)
        EXPECT_LE(rank.largest_message_bytes, 5008 + kPieceOverhead) << "rank " << rank.rank;
}

TEST(Pieces, serialised_results_travel_in_pieces_too) {
    const auto text = [](std::size_t i) {
        return std::string(50 + i % 70, static_cast<char>('A' + i % 26));
    };
    for (bool range_body : {false, true}) {
        const PieceRun run = run_in_pieces("master_worker", "gss", 400, 1024, range_body, text);
        EXPECT_TRUE(run.results_right) << "range body " << range_body;
        for (const auto& rank : run.ranks)
            EXPECT_LE(rank.largest_message_bytes, 1024 + 200 + kPieceOverhead) << "rank " << rank.rank;
    }
}

TEST(Options, max_message_bytes_out_of_range_is_a_config_error) {
    for (std::size_t bytes : {std::size_t{0}, std::size_t{1023}, (std::size_t{1} << 30U) + 1}) {
        const auto errors = errors_of(2, [&](wq::Transport& transport) {
            wq::Options options;
            options.max_message_bytes = bytes;
            wq::for_each(
                transport, 10, [](std::size_t) {}, options);
        });
        for (const auto& error : errors)
            EXPECT_NE(error.find("from 1 KiB to 1 GiB"), std::string::npos) << bytes << ": " << error;
    }
}

// Prefetch requests are answered with single items while the worker holds a sized chunk: with
// fixed:20 chunks and prefetch 2, every worker's chunks are 20 items and 1 item, never two of 20 in
// hand at once, and the run still delivers every item.
TEST(MasterWorker, prefetch_gets_single_items_beside_one_sized_chunk) {
    std::vector<wq::TraceEvent> events;
    std::vector<std::size_t> results;
    wq::run_in_process(3, [&](wq::Transport& transport) {
        wq::Options options;
        options.chunk = "fixed:20";
        options.prefetch = 2;
        options.trace = true;
        wq::RunReport report;
        auto values = wq::map(
            transport, 500, [](std::size_t i) { return i + 1; }, options, &report);
        if (transport.rank() == 0) {
            events = report.events;
            results = std::move(values);
        }
    });
    ASSERT_EQ(results.size(), 500U);
    EXPECT_EQ(results[499], 500U);
    std::size_t sized = 0;
    std::size_t single = 0;
    for (const auto& event : events) {
        if (event.kind != wq::TraceKind::assign)
            continue;
        const bool tail = event.first + event.count == 500;  // the policy's last chunk takes what is left
        EXPECT_TRUE(event.count == 20 || event.count == 1 || (tail && event.count < 20))
            << "chunk of " << event.count << " at " << event.first;
        (event.count == 20 ? sized : single) += 1;
    }
    EXPECT_GT(sized, 0U);
    EXPECT_GT(single, 0U) << "prefetch requests got single items";
}

// master_worker sends one message each way per chunk: rank 1's worker sends hello, its first
// 1 + prefetch requests alone, then one result message per chunk (which carries the next request),
// and done; nothing else.
TEST(MasterWorker, one_message_per_chunk_each_way) {
    for (int prefetch : {0, 1, 2, 3}) {
        std::vector<wq::RankStats> ranks;
        wq::run_in_process(2, [&](wq::Transport& transport) {
            wq::Options options;
            options.chunk = "ss";
            options.prefetch = prefetch;
            wq::RunReport report;
            (void)wq::map(
                transport, 500, [](std::size_t i) { return i; }, options, &report);
            if (transport.rank() == 0)
                ranks = report.ranks;
        });
        ASSERT_EQ(ranks.size(), 2U);
        const wq::RankStats& worker = ranks[1];
        EXPECT_EQ(worker.messages, 1 + (1 + static_cast<std::uint64_t>(prefetch)) + worker.chunks + 1)
            << "prefetch " << prefetch << ": " << worker.chunks << " chunks";
    }
}

// A worker holds at most one chunk sized by the policy; its prefetch requests get single items. So
// the first P sized chunks (FAC2's first batch, the largest) go to P different workers, although
// rank 0's requests always reach the master first. (A worker that has finished its chunk may ask
// for the next at once: the body's first item waits until every rank has begun one, so that no
// chunk is finished before every worker has its first.)
TEST(MasterWorker, the_first_batch_goes_to_every_worker_once_whatever_the_prefetch) {
    for (int ranks : {2, 3, 4}) {
        for (int prefetch : {1, 3}) {
            std::vector<wq::TraceEvent> events;
            std::latch everyone_started(ranks);
            wq::run_in_process(ranks, [&](wq::Transport& transport) {
                wq::Options options;
                options.chunk = "fac2";
                options.prefetch = prefetch;
                options.trace = true;
                wq::RunReport report;
                bool started = false;
                (void)wq::map(
                    transport, 400,
                    [&](std::size_t i) {
                        if (!std::exchange(started, true))
                            everyone_started.arrive_and_wait();
                        return i;
                    },
                    options, &report);
                if (transport.rank() == 0)
                    events = report.events;
            });
            std::vector<int> first_batch;
            for (const auto& event : events) {
                if (event.kind != wq::TraceKind::assign)
                    continue;
                if (event.count > 1 && first_batch.size() < static_cast<std::size_t>(ranks))
                    first_batch.push_back(event.to);
            }
            std::sort(first_batch.begin(), first_batch.end());
            std::vector<int> every_worker(static_cast<std::size_t>(ranks));
            std::iota(every_worker.begin(), every_worker.end(), 0);
            EXPECT_EQ(first_batch, every_worker) << ranks << " ranks, prefetch " << prefetch;
        }
    }
}

// A chunk policy of the user's own: every chunk is three items.
class ThreeAtATime final : public wq::ChunkPolicy {
public:
    std::size_t next(const wq::ChunkRequest& request) override {
        return std::min<std::size_t>(3, request.remaining_items);
    }
    [[nodiscard]] std::string name() const override { return "three"; }
};

TEST(ChunkPolicySpec, a_users_own_policy_object_schedules_the_run) {
    std::vector<wq::TraceEvent> events;
    std::vector<std::size_t> results;
    wq::run_in_process(3, [&](wq::Transport& transport) {
        wq::Options options;
        options.chunk = wq::ChunkPolicySpec("three", [](int) { return std::make_unique<ThreeAtATime>(); });
        options.prefetch = 0;  // every chunk from the policy (prefetch requests would get single items)
        options.trace = true;
        wq::RunReport report;
        auto values = wq::map(
            transport, 100, [](std::size_t i) { return i * i; }, options, &report);
        if (transport.rank() == 0) {
            events = report.events;
            results = std::move(values);
        }
    });
    ASSERT_EQ(results.size(), 100U);
    for (std::size_t i = 0; i < 100; ++i)
        ASSERT_EQ(results[i], i * i);
    std::size_t assigned = 0;
    for (const auto& event : events) {
        if (event.kind != wq::TraceKind::assign)
            continue;
        ++assigned;
        EXPECT_EQ(event.count, event.first == 99 ? 1U : 3U) << "chunk at " << event.first;
    }
    EXPECT_EQ(assigned, 34U);
}

TEST(ChunkPolicySpec, ranks_with_different_own_policies_are_told) {
    const auto errors = errors_of(2, [](wq::Transport& transport) {
        wq::Options options;
        options.chunk = wq::ChunkPolicySpec(transport.rank() == 0 ? "three" : "four",
                                            [](int) { return std::make_unique<ThreeAtATime>(); });
        wq::for_each(
            transport, 10, [](std::size_t) {}, options);
    });
    for (const auto& error : errors)
        EXPECT_NE(error.find("chunk policy 'three' but rank 1 has 'four'"), std::string::npos) << error;
}

TEST(ChunkPolicySpec, a_malformed_specification_is_a_config_error_on_every_rank) {
    const auto errors = errors_of(3, [](wq::Transport& transport) {
        wq::Options options;
        options.chunk = "fixed:0";
        wq::for_each(
            transport, 10, [](std::size_t) {}, options);
    });
    for (const auto& error : errors)
        EXPECT_NE(error.find("ConfigError: chunk policy 'fixed:0'"), std::string::npos) << error;
}

TEST(Strategy, kinds_and_names) {
    for (const auto& name : wq::strategy_names()) {
        const wq::Strategy by_name(name);
        ASSERT_TRUE(by_name.kind().has_value()) << name;
        EXPECT_EQ(wq::strategy_name(*by_name.kind()), name);
        EXPECT_EQ(wq::Strategy(*by_name.kind()), by_name);
    }
    EXPECT_FALSE(wq::Strategy("bogus").kind().has_value());
    EXPECT_THROW((void)wq::parse_strategy("bogus"), wq::ConfigError);
    std::vector<int> results;
    wq::run_in_process(2, [&](wq::Transport& transport) {
        wq::Options options;
        options.strategy = wq::StrategyKind::adaptive;
        auto values = wq::map(
            transport, 20, [](std::size_t i) { return static_cast<int>(i) - 5; }, options);
        if (transport.rank() == 0)
            results = std::move(values);
    });
    ASSERT_EQ(results.size(), 20U);
    EXPECT_EQ(results[19], 14);
}

}  // namespace
