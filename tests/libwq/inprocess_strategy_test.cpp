// Every strategy and chunk policy on the in-process transport (ranks as threads): every item is
// computed exactly once and every result reaches rank 0 at the right index, at 1..16 ranks, for the
// awkward item counts, with random per-item delays that reorder the work, and with the coordinator
// on its own thread, inline on a transport that allows one thread only, and on a rank of its own.

#include <atomic>
#include <chrono>
#include <mutex>
#include <ostream>
#include <random>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <wq/testing.hpp>
#include <wq/wq.hpp>

namespace {

struct Case {
    std::string strategy;
    std::string chunk;
};

// GoogleTest's text for a case, in ctest's names and tests/test-cases (its default would be the
// struct's bytes, string pointers included, which differ from build to build).
void PrintTo(const Case& c, std::ostream* out) { *out << c.strategy << "/" << c.chunk; }

std::vector<Case> all_cases() {
    std::vector<Case> cases;
    for (const auto& strategy : wq::strategy_names()) {
        if (strategy != "master_worker") {
            cases.push_back({strategy, "fac2"});
            continue;
        }
        for (const char* chunk : {"ss", "fixed:3", "gss", "tss", "fac2", "awf-b", "awf-c", "af"}) {
            cases.push_back({strategy, chunk});
        }
    }
    return cases;
}

// Where the coordinator runs, and whether the transport allows a second thread.
struct Placement {
    wq::CoordinatorMode mode;
    bool threads;  // the in-process transport's thread support
};

const Placement kPlacements[] = {{wq::CoordinatorMode::thread, true},
                                 {wq::CoordinatorMode::automatic, false},  // inline: one thread only
                                 {wq::CoordinatorMode::dedicated, true}};

std::string describe(const Placement& placement) {
    return std::string(wq::coordinator_mode_name(placement.mode)) +
           (placement.threads ? "" : " (one thread)");
}

// Runs a map over `items` items at `ranks` ranks and checks exactly-once and placement.
void check_exactly_once(const Case& c, int ranks, std::size_t items, bool delays, std::uint64_t seed,
                        Placement placement = kPlacements[0]) {
    if (placement.mode == wq::CoordinatorMode::dedicated && ranks < 2)
        return;
    std::vector<std::atomic<int>> computed(items);
    std::vector<std::uint64_t> results;
    wq::RunReport report;
    wq::run_in_process(
        ranks,
        [&](wq::Transport& transport) {
            wq::Options options;
            options.strategy = c.strategy;
            options.chunk = c.chunk;
            options.coordinator = placement.mode;
            wq::testing::Heterogeneity heterogeneity;
            if (delays) {
                heterogeneity.random_delay_s = 200e-6;
                heterogeneity.delay_seed = seed;
            }
            wq::RunReport local;
            auto values = wq::map(transport, items,
                                  wq::testing::with_heterogeneity(
                                      [&](std::size_t item) {
                                          computed[item].fetch_add(1);
                                          return std::uint64_t{item * 2654435761ULL};
                                      },
                                      heterogeneity, transport.rank()),
                                  options, &local);
            if (transport.rank() == 0) {
                results = std::move(values);
                report = std::move(local);
            } else {
                EXPECT_TRUE(values.empty()) << "only rank 0 holds results";
            }
        },
        placement.threads);
    const std::string where = c.strategy + "/" + c.chunk + " P=" + std::to_string(ranks) +
                              " N=" + std::to_string(items) + " coordinator " + describe(placement) +
                              (delays ? " delay seed " + std::to_string(seed) : "");
    ASSERT_EQ(results.size(), items) << where;
    for (std::size_t item = 0; item < items; ++item) {
        // Options::reissue is on (the default): an idle rank may compute a copy of an item another
        // rank holds; the item is still delivered once, with its own bits.
        ASSERT_GE(computed[item].load(), 1) << where << " item " << item;
        ASSERT_EQ(results[item], item * 2654435761ULL) << where << " item " << item;
    }
    ASSERT_EQ(report.ranks.size(), static_cast<std::size_t>(ranks)) << where;
    std::size_t total = 0;
    for (const auto& r : report.ranks)
        total += r.items - r.duplicate_items;  // each item counted once
    EXPECT_EQ(total, items) << where;
    const wq::CoordinatorMode expected =
        placement.mode == wq::CoordinatorMode::automatic
            ? (placement.threads ? wq::CoordinatorMode::thread : wq::CoordinatorMode::inline_)
            : placement.mode;
    EXPECT_EQ(report.coordinator, expected) << where;
    if (placement.mode == wq::CoordinatorMode::dedicated) {
        EXPECT_EQ(report.ranks[0].items, 0U) << where << ": a dedicated coordinator computes nothing";
    }
}

class InProcessStrategy : public ::testing::TestWithParam<Case> {};

TEST_P(InProcessStrategy, every_item_exactly_once_at_awkward_sizes) {
    for (const Placement& placement : kPlacements) {
        for (int ranks : {1, 2, 3, 4, 7}) {
            for (std::size_t items : {std::size_t{0}, std::size_t{1}, std::size_t(ranks - 1),
                                      std::size_t(ranks), std::size_t{97}}) {
                check_exactly_once(GetParam(), ranks, items, false, 0, placement);
            }
        }
    }
}

TEST_P(InProcessStrategy, every_item_exactly_once_with_random_delays_up_to_16_ranks) {
    for (int ranks = 1; ranks <= 16; ++ranks) {
        check_exactly_once(GetParam(), ranks, 60, true, static_cast<std::uint64_t>(ranks));
    }
}

TEST_P(InProcessStrategy, every_item_exactly_once_with_random_delays_inline_and_dedicated) {
    for (const Placement& placement : {kPlacements[1], kPlacements[2]}) {
        for (int ranks : {2, 3, 5, 8}) {
            check_exactly_once(GetParam(), ranks, 60, true, static_cast<std::uint64_t>(ranks) * 31,
                               placement);
        }
    }
}

TEST_P(InProcessStrategy, many_empty_items) {
    std::atomic<std::size_t> count{0};
    wq::run_in_process(3, [&](wq::Transport& transport) {
        wq::Options options;
        options.strategy = GetParam().strategy;
        options.chunk = GetParam().chunk;
        wq::for_each(
            transport, 100000, [&](std::size_t) { count.fetch_add(1, std::memory_order_relaxed); }, options);
    });
    EXPECT_EQ(count.load(), 100000U);
}

INSTANTIATE_TEST_SUITE_P(AllStrategies, InProcessStrategy, ::testing::ValuesIn(all_cases()),
                         [](const auto& param_info) {
                             std::string name = param_info.param.strategy + "_" + param_info.param.chunk;
                             for (char& ch : name) {
                                 if (!std::isalnum(static_cast<unsigned char>(ch)))
                                     ch = '_';
                             }
                             return name;
                         });

TEST(InProcessErrors, exception_on_one_rank_ends_the_run_on_all) {
    for (const auto& strategy : wq::strategy_names()) {
        std::vector<std::string> messages(3);
        std::vector<int> kinds(3, 0);  // 1 RemoteError, 2 AbortedError
        wq::run_in_process(3, [&](wq::Transport& transport) {
            wq::Options options;
            options.strategy = strategy;
            try {
                (void)wq::map(
                    transport, 200,
                    [&](std::size_t item) {
                        if (item == 150)
                            throw std::runtime_error("item 150 is cursed");
                        std::this_thread::sleep_for(std::chrono::microseconds(50));
                        return item;
                    },
                    options);
            } catch (const wq::RemoteError& e) {
                kinds[static_cast<std::size_t>(transport.rank())] = 1;
                messages[static_cast<std::size_t>(transport.rank())] = e.what();
            } catch (const wq::AbortedError& e) {
                kinds[static_cast<std::size_t>(transport.rank())] = 2;
                messages[static_cast<std::size_t>(transport.rank())] = e.what();
            }
        });
        EXPECT_EQ(kinds[0], 1) << strategy;
        EXPECT_NE(messages[0].find("item 150 is cursed"), std::string::npos)
            << strategy << ": " << messages[0];
        for (int r = 1; r < 3; ++r) {
            EXPECT_EQ(kinds[static_cast<std::size_t>(r)], 2) << strategy << " rank " << r;
            EXPECT_NE(messages[static_cast<std::size_t>(r)].find("item 150 is cursed"), std::string::npos)
                << strategy;
        }
    }
}

TEST(InProcessErrors, mismatched_configuration_is_reported_on_every_rank) {
    std::vector<std::string> messages(3);
    wq::run_in_process(3, [&](wq::Transport& transport) {
        wq::Options options;
        options.chunk = transport.rank() == 2 ? "gss" : "fac2";
        try {
            wq::for_each(
                transport, 10, [](std::size_t) {}, options);
        } catch (const wq::ConfigError& e) {
            messages[static_cast<std::size_t>(transport.rank())] = e.what();
        }
    });
    for (const auto& message : messages) {
        EXPECT_NE(message.find("rank 2 has 'gss'"), std::string::npos) << message;
    }
}

TEST(InProcessErrors, mismatched_item_count_is_reported) {
    std::vector<std::string> messages(2);
    wq::run_in_process(2, [&](wq::Transport& transport) {
        try {
            wq::for_each(transport, transport.rank() == 0 ? 10 : 11, [](std::size_t) {});
        } catch (const wq::ConfigError& e) {
            messages[static_cast<std::size_t>(transport.rank())] = e.what();
        }
    });
    for (const auto& message : messages)
        EXPECT_NE(message.find("items '10'"), std::string::npos) << message;
}

TEST(InProcessErrors, unknown_strategy_on_one_rank_fails_all_without_hanging) {
    std::vector<std::string> messages(4);
    wq::run_in_process(4, [&](wq::Transport& transport) {
        wq::Options options;
        if (transport.rank() == 3)
            options.strategy = "bogus";
        try {
            wq::for_each(
                transport, 10, [](std::size_t) {}, options);
        } catch (const wq::ConfigError& e) {
            messages[static_cast<std::size_t>(transport.rank())] = e.what();
        }
    });
    for (const auto& message : messages)
        EXPECT_NE(message.find("unknown strategy 'bogus'"), std::string::npos) << message;
}

TEST(InProcessTransport, runs_can_follow_an_aborted_run_on_the_same_transport) {
    wq::run_in_process(3, [&](wq::Transport& transport) {
        bool threw = false;
        try {
            wq::for_each(transport, 50, [](std::size_t item) {
                if (item == 10)
                    throw std::runtime_error("boom");
            });
        } catch (const wq::Error& e) {
            threw = std::string_view(e.what()).find("boom") != std::string_view::npos;
        }
        EXPECT_TRUE(threw) << "rank " << transport.rank() << ": the first run must end with the item's error";
        auto values = wq::map(transport, 50, [](std::size_t item) { return int(item); });
        if (transport.rank() == 0) {
            ASSERT_EQ(values.size(), 50U);
            EXPECT_EQ(values[49], 49);
        }
    });
}

TEST(Results, range_body_and_non_trivial_results_round_trip) {
    wq::run_in_process(3, [&](wq::Transport& transport) {
        auto rows = wq::map(transport, 20, [](wq::Range range) {
            std::vector<std::vector<double>> out;
            for (std::size_t i = range.first; i < range.end(); ++i)
                out.emplace_back(i + 1, double(i));
            return out;
        });
        auto texts = wq::map(transport, 20, [](std::size_t i) { return std::string(i, 'x'); });
        if (transport.rank() == 0) {
            for (std::size_t i = 0; i < 20; ++i) {
                ASSERT_EQ(rows[i].size(), i + 1);
                EXPECT_EQ(rows[i].back(), double(i));
                EXPECT_EQ(texts[i], std::string(i, 'x'));
            }
        }
    });
}

TEST(Slowdown, parses_and_rejects) {
    EXPECT_EQ(wq::testing::parse_slowdown("1=3", 2), (std::vector<double>{1.0, 3.0}));
    EXPECT_EQ(wq::testing::parse_slowdown("0=2,2=1.5", 3), (std::vector<double>{2.0, 1.0, 1.5}));
    EXPECT_TRUE(wq::testing::parse_slowdown("", 2).empty());
    for (const char* bad : {"1", "=3", "1=", "x=3", "1=0.5", "2=3", "1=3x", "-1=2"}) {
        EXPECT_THROW((void)wq::testing::parse_slowdown(bad, 2), wq::ConfigError) << bad;
    }
}

}  // namespace
