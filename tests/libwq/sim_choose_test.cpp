// Strategy auto's simulator (wq/sim_choose.hpp): every candidate simulated on the problem's costs and
// speeds, the shortest prediction chosen, the default first so that it wins ties, and the time budget
// respected (candidates left out, or none simulated and the default used, with a warning).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <wq/auto_strategy.hpp>
#include <wq/sim_choose.hpp>

#include "sim_test_settings.hpp"

namespace {

// The machine of every simulation here: the default, with the SimGrid settings of WQ_SIM_TEST_CFG
// (sim_test_settings.hpp).
wq::sim::Config test_machine() {
    wq::sim::Config machine;
    machine.simgrid_config = wq::test::sim_test_settings();
    return machine;
}

// N items at P ranks of the given speeds; the costs rise steeply towards the end (the last tenth of
// the items holds most of the work), which a static block split handles badly.
wq::AutoProblem skewed_problem(std::size_t items, std::vector<double> speeds) {
    wq::AutoProblem problem;
    problem.items = items;
    problem.ranks = static_cast<int>(speeds.size());
    problem.rank_speeds = std::move(speeds);
    problem.item_s.resize(items);
    for (std::size_t i = 0; i < items; ++i)
        problem.item_s[i] = i >= items - items / 10 ? 20e-3 : 1e-3;
    problem.options.strategy = "auto";
    problem.budget_s = 1e6;  // unlimited
    return problem;
}

TEST(SimChoose, candidates_start_with_the_default_and_cover_every_strategy) {
    wq::AutoProblem problem = skewed_problem(100, {1.0, 1.0});
    const std::vector<wq::sim::Candidate> equal = wq::sim::auto_candidates(problem);
    ASSERT_FALSE(equal.empty());
    EXPECT_EQ(equal.front().strategy, "master_worker");
    EXPECT_EQ(equal.front().chunk, std::string(wq::default_chunk_policy));
    for (const std::string& strategy : wq::strategy_names()) {
        EXPECT_TRUE(std::any_of(equal.begin(), equal.end(), [&](const auto& c) {
            return c.strategy == strategy;
        })) << strategy;
    }
    for (const char* chunk : {"ss", "mfsc", "gss", "tss", "fac2", "awf-b", "awf-c", "awf-d", "awf-e", "af"}) {
        EXPECT_TRUE(std::any_of(equal.begin(), equal.end(), [&](const auto& c) { return c.chunk == chunk; }))
            << chunk;
    }
    // Unequal speeds add weighted factoring with those weights; groups leave only master_worker.
    problem.rank_speeds = {1.5, 0.5};
    const std::vector<wq::sim::Candidate> unequal = wq::sim::auto_candidates(problem);
    EXPECT_TRUE(
        std::any_of(unequal.begin(), unequal.end(), [](const auto& c) { return c.chunk == "wf:1.5,0.5"; }));
    problem.options.group_size = 2;
    for (const auto& c : wq::sim::auto_candidates(problem))
        EXPECT_EQ(c.strategy, "master_worker");
}

TEST(SimChoose, picks_the_shortest_prediction) {
    const wq::AutoProblem problem = skewed_problem(400, {1.0, 1.0, 1.0, 1.0});
    const wq::AutoChoice choice = wq::sim::choose_strategy(problem, test_machine());
    ASSERT_EQ(choice.candidates.size(), wq::sim::auto_candidates(problem).size());
    double best = INFINITY;
    double block = NAN;
    for (const wq::CandidatePrediction& c : choice.candidates) {
        ASSERT_FALSE(std::isnan(c.predicted_makespan_s)) << c.strategy << " " << c.chunk << ": " << c.note;
        best = std::min(best, c.predicted_makespan_s);
        if (c.strategy == "static_block")
            block = c.predicted_makespan_s;
    }
    const auto chosen = std::find_if(choice.candidates.begin(), choice.candidates.end(), [&](const auto& c) {
        return c.strategy == choice.strategy &&
               c.chunk == (choice.strategy == "master_worker" ? choice.chunk : "");
    });
    ASSERT_NE(chosen, choice.candidates.end());
    EXPECT_EQ(chosen->predicted_makespan_s, best);
    // The work is 360 x 1 ms + 40 x 20 ms = 1.16 s: ideal 0.29 s on 4 ranks; static_block puts all
    // 0.8 s of the heavy tail on rank 3, so it must be predicted far worse than the best.
    EXPECT_GT(best, 0.29);
    EXPECT_LT(best, 0.29 * 1.25);
    EXPECT_GT(block, 0.8);
    EXPECT_NE(choice.strategy, "static_block");
    EXPECT_NE(choice.why.find("strategy auto chose"), std::string::npos) << choice.why;
}

TEST(SimChoose, a_fast_rank_gets_its_share_in_the_prediction) {
    // Uniform items on ranks of speeds 1.5 and 0.5: the ideal is 1 s of work over a speed sum of 2.
    wq::AutoProblem problem = skewed_problem(1000, {1.5, 0.5});
    std::fill(problem.item_s.begin(), problem.item_s.end(), 2e-3);
    const double dynamic = wq::sim::simulate_candidate(problem, {"master_worker", "awf-c"}, test_machine());
    const double block = wq::sim::simulate_candidate(problem, {"static_block", ""}, test_machine());
    EXPECT_NEAR(dynamic, 1.0, 0.1);
    EXPECT_NEAR(block, 2.0, 0.05);  // rank 1 computes half the items at half speed
}

TEST(SimChoose, each_items_result_crosses_rank_0s_link_in_the_prediction) {
    // 4000 items of 0.1 ms at 64 ranks: 6 ms of work a rank. With 64 KiB results, 262 MB reach rank
    // 0 through its 1.25 GB/s link: at least 0.21 s, whatever the strategy.
    wq::AutoProblem problem = skewed_problem(4000, std::vector<double>(64, 1.0));
    std::fill(problem.item_s.begin(), problem.item_s.end(), 1e-4);
    const wq::sim::Config machine = test_machine();
    const double without = wq::sim::simulate_candidate(problem, {"master_worker", "fac2"}, machine);
    problem.result_bytes_per_item = 65536.0;
    const double with = wq::sim::simulate_candidate(problem, {"master_worker", "fac2"}, machine);
    EXPECT_LT(without, 0.05);
    EXPECT_GE(with, 4000.0 * 65536.0 / machine.bandwidth_Bps);
}

TEST(SimChoose, a_tiny_budget_skips_the_simulation_with_a_warning) {
    wq::AutoProblem problem = skewed_problem(400, {1.0, 1.0});
    problem.budget_s = 1e-6;
    const wq::AutoChoice choice = wq::sim::choose_strategy(problem, test_machine());
    EXPECT_EQ(choice.strategy, "master_worker");
    EXPECT_EQ(choice.chunk, std::string(wq::default_chunk_policy));
    EXPECT_NE(choice.why.find("skipped"), std::string::npos) << choice.why;
    for (const wq::CandidatePrediction& c : choice.candidates) {
        EXPECT_TRUE(std::isnan(c.predicted_makespan_s));
        EXPECT_NE(c.note.find("budget"), std::string::npos);
    }
}

}  // namespace
