// Strategy "auto" without a simulator (wq/auto_strategy.hpp): the speeds it reads off a cost map, the
// default it falls back to and why, the loop's cost map recorded for the next call, and a chooser's
// answer (or failure) reaching every rank with the results unchanged.

#include <cmath>
#include <cstddef>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <wq/auto_strategy.hpp>
#include <wq/error.hpp>
#include <wq/inprocess_transport.hpp>
#include <wq/loop_history.hpp>
#include <wq/wq.hpp>

namespace {

// A smooth cost profile (neighbours cost about the same) computed in chunks of 10 round-robin by
// ranks of the given speeds: what a master_worker run's cost map looks like.
std::vector<wq::ItemCost> measured_map(std::size_t items, const std::vector<double>& speeds) {
    std::vector<wq::ItemCost> costs(items);
    for (std::size_t i = 0; i < items; ++i) {
        const int rank = static_cast<int>((i / 10) % speeds.size());
        const double work_s = 1e-3 * (1.5 + std::sin(static_cast<double>(i) / 40.0));
        costs[i] = wq::ItemCost{rank, work_s / speeds[static_cast<std::size_t>(rank)]};
    }
    return costs;
}

TEST(EstimateRankSpeeds, recovers_the_ratios_of_a_measured_map) {
    // Speeds 2 : 1 : 1, normalised to mean 1: 1.5, 0.75, 0.75.
    const std::vector<double> speeds = wq::estimate_rank_speeds(measured_map(3000, {2.0, 1.0, 1.0}), 3);
    ASSERT_EQ(speeds.size(), 3u);
    EXPECT_NEAR(speeds[0], 1.5, 0.03);
    EXPECT_NEAR(speeds[1], 0.75, 0.03);
    EXPECT_NEAR(speeds[2], 0.75, 0.03);
}

TEST(EstimateRankSpeeds, equal_ranks_and_unknown_ranks_count_as_one) {
    const std::vector<double> equal = wq::estimate_rank_speeds(measured_map(2000, {1.0, 1.0}), 2);
    EXPECT_NEAR(equal[0], 1.0, 0.02);
    EXPECT_NEAR(equal[1], 1.0, 0.02);
    // Rank 2 computed nothing: it counts at the mean; an empty map says nothing.
    const std::vector<double> three = wq::estimate_rank_speeds(measured_map(2000, {1.0, 3.0}), 3);
    EXPECT_NEAR(three[1] / three[0], 3.0, 0.1);
    EXPECT_NEAR(three[2], 3.0 * 1.0 / (three[0] + three[1] + 1.0), 0.05);
    EXPECT_EQ(wq::estimate_rank_speeds({}, 2), (std::vector<double>{1.0, 1.0}));
}

// Runs wq::map of item -> 3 * item + 1 with `options` on `ranks` in-process ranks; checks the
// results and returns rank 0's report.
wq::RunReport run_auto(int ranks, std::size_t items, const wq::Options& options) {
    wq::RunReport report0;
    std::mutex mutex;
    wq::run_in_process(ranks, [&](wq::Transport& transport) {
        wq::RunReport report;
        const std::vector<std::size_t> results = wq::map(
            transport, items, [](std::size_t item) { return 3 * item + 1; }, options, &report);
        if (transport.rank() == 0) {
            ASSERT_EQ(results.size(), items);
            for (std::size_t i = 0; i < items; ++i)
                ASSERT_EQ(results[i], 3 * i + 1) << "item " << i;
            const std::lock_guard lock(mutex);
            report0 = report;
        }
        // Every rank knows what ran.
        EXPECT_FALSE(report.chosen_strategy.empty());
    });
    return report0;
}

// Installs a chooser for one test and removes it afterwards.
struct ChooserScope {
    explicit ChooserScope(wq::StrategyChooser chooser) { wq::set_strategy_chooser(std::move(chooser)); }
    ~ChooserScope() { wq::set_strategy_chooser(nullptr); }
    ChooserScope(const ChooserScope&) = delete;
    ChooserScope& operator=(const ChooserScope&) = delete;
};

TEST(AutoStrategy, without_a_cost_map_it_is_the_default_and_says_why) {
    wq::Options options;
    options.strategy = "auto";
    const wq::RunReport report = run_auto(3, 500, options);
    EXPECT_EQ(report.chosen_strategy, "master_worker");
    EXPECT_EQ(report.chosen_chunk, std::string(wq::default_chunk_policy));
    EXPECT_NE(report.auto_note.find("no cost map"), std::string::npos) << report.auto_note;
    EXPECT_TRUE(report.candidates.empty());
}

TEST(AutoStrategy, without_a_chooser_it_is_the_default_and_says_why) {
    wq::Options options;
    options.strategy = "auto";
    options.chunk = "gss";  // the default's policy is the caller's
    options.loop = std::make_shared<wq::LoopHistory>();
    options.loop->costs.assign(400, wq::ItemCost{0, 1e-3});
    const wq::RunReport report = run_auto(2, 400, options);
    EXPECT_EQ(report.chosen_strategy, "master_worker");
    EXPECT_EQ(report.chosen_chunk, "gss");
    EXPECT_NE(report.auto_note.find("no simulator"), std::string::npos) << report.auto_note;
}

TEST(AutoStrategy, the_loop_records_its_costs_and_the_next_call_uses_them) {
    std::vector<wq::AutoProblem> asked;
    const ChooserScope scope([&](const wq::AutoProblem& problem) {
        asked.push_back(problem);
        wq::AutoChoice choice;
        choice.strategy = "static_cyclic";
        choice.candidates.push_back({"static_cyclic", "", 0.5, ""});
        choice.why = "test chooser";
        return choice;
    });
    wq::Options options;
    options.strategy = "auto";
    options.loop = std::make_shared<wq::LoopHistory>();
    const wq::RunReport first = run_auto(3, 300, options);
    EXPECT_EQ(first.chosen_strategy, "master_worker");  // no map yet
    EXPECT_TRUE(asked.empty());
    ASSERT_EQ(options.loop->costs.size(), 300u);  // recorded for the next call
    EXPECT_TRUE(first.costs.empty());             // not asked for: kept in the loop only
    // And the results' size, which the chooser's simulations send: a std::size_t per item, raw.
    const double first_bytes = options.loop->result_bytes_per_item;
    EXPECT_NEAR(first_bytes, static_cast<double>(sizeof(std::size_t)), 1.0);

    const wq::RunReport second = run_auto(3, 300, options);
    ASSERT_EQ(asked.size(), 1u);
    EXPECT_EQ(asked[0].items, 300u);
    EXPECT_EQ(asked[0].ranks, 3);
    EXPECT_EQ(asked[0].item_s.size(), 300u);
    EXPECT_EQ(asked[0].result_bytes_per_item, first_bytes);
    ASSERT_EQ(asked[0].rank_speeds.size(), 3u);
    // 1 % of the predicted run, less what the choice spent before it asked (here, with items of
    // nanoseconds, that may be all of it).
    double work_s = 0.0;
    for (const double s : asked[0].item_s)
        work_s += s;
    EXPECT_GE(asked[0].budget_s, 0.0);
    EXPECT_LE(asked[0].budget_s, 0.01 * work_s / 3.0 + 1e-12);
    EXPECT_EQ(second.chosen_strategy, "static_cyclic");
    EXPECT_EQ(second.chosen_chunk, "");
    EXPECT_EQ(second.auto_note, "test chooser");
    ASSERT_EQ(second.candidates.size(), 1u);
    // A map of another item count is not used.
    const wq::RunReport other = run_auto(3, 200, options);
    EXPECT_EQ(other.chosen_strategy, "master_worker");
    EXPECT_NE(other.auto_note.find("300 items"), std::string::npos) << other.auto_note;
}

TEST(AutoStrategy, a_failing_or_confused_chooser_gives_the_default) {
    wq::Options options;
    options.strategy = "auto";
    options.loop = std::make_shared<wq::LoopHistory>();
    options.loop->costs.assign(100, wq::ItemCost{1, 2e-3});
    {
        const ChooserScope scope(
            [](const wq::AutoProblem&) -> wq::AutoChoice { throw std::runtime_error("no engine"); });
        const wq::RunReport report = run_auto(2, 100, options);
        EXPECT_EQ(report.chosen_strategy, "master_worker");
        EXPECT_NE(report.auto_note.find("no engine"), std::string::npos) << report.auto_note;
    }
    {
        const ChooserScope scope([](const wq::AutoProblem&) {
            wq::AutoChoice choice;
            choice.strategy = "bogus";
            return choice;
        });
        const wq::RunReport report = run_auto(2, 100, options);
        EXPECT_EQ(report.chosen_strategy, "master_worker");
        EXPECT_NE(report.auto_note.find("bogus"), std::string::npos) << report.auto_note;
    }
}

TEST(AutoStrategy, a_budget_out_of_range_is_a_config_error) {
    for (const double budget : {0.0, -0.5, 1.5, std::nan("")}) {
        wq::Options options;
        options.strategy = "auto";
        options.auto_budget = budget;
        EXPECT_THROW(run_auto(2, 10, options), wq::ConfigError) << budget;
    }
}

}  // namespace
