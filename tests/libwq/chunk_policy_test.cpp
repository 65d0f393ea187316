// Tests of the chunk-size policies of master-worker self-scheduling: each pure rule against its published
// formula on hand-computed sequences, the state the policies keep, a run-to-completion property for every
// policy over many (N, P), and the parsing of policy specifications.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <deque>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <wq/chunk/af.hpp>
#include <wq/chunk/awf.hpp>
#include <wq/chunk/awf_time_step.hpp>
#include <wq/chunk/fac2.hpp>
#include <wq/chunk/fixed.hpp>
#include <wq/chunk/gss.hpp>
#include <wq/chunk/mfsc.hpp>
#include <wq/chunk/ss.hpp>
#include <wq/chunk/tss.hpp>
#include <wq/chunk/wf.hpp>
#include <wq/chunk_policy.hpp>
#include <wq/error.hpp>
#include <wq/loop_history.hpp>

namespace {

using wq::ChunkPolicy;
using wq::ChunkReport;
using wq::ChunkRequest;

ChunkRequest request(std::size_t total, std::size_t remaining, int workers, int worker) {
    ChunkRequest r;
    r.total_items = total;
    r.remaining_items = remaining;
    r.workers = workers;
    r.worker = worker;
    return r;
}

// A report for `items` items whose times have mean `mean_s` and standard deviation `sd_s` (so that the
// per-item variance AF estimates is known exactly).
ChunkReport report(int worker, std::size_t items, double mean_s, double sd_s) {
    const auto n = static_cast<double>(items);
    ChunkReport r;
    r.worker = worker;
    r.items = items;
    r.busy_s = n * mean_s;
    r.sum_sq_item_s = n * (mean_s * mean_s + sd_s * sd_s);
    return r;
}

// The sizes a policy hands out when one worker asks at a time, round-robin from worker 0, until N is
// gone (no reports).
std::vector<std::size_t> sizes_round_robin(ChunkPolicy& policy, std::size_t total, int workers) {
    std::vector<std::size_t> sizes;
    std::size_t remaining = total;
    for (int worker = 0; remaining > 0; worker = (worker + 1) % workers) {
        const std::size_t size = policy.next(request(total, remaining, workers, worker));
        sizes.push_back(size);
        remaining -= std::min(size, remaining);
    }
    return sizes;
}

std::vector<std::size_t> sizes_round_robin(const std::string& spec, std::size_t total, int workers) {
    const auto policy = wq::make_chunk_policy(spec, workers);
    return sizes_round_robin(*policy, total, workers);
}

// How the simulated workers report their chunks.
enum class Feedback {
    none,       // never
    immediate,  // right after the chunk, workers of three speeds with item-time variance
    delayed,    // one full round late (as with prefetching: a worker asks before it reports)
    zero_time,  // immediately, but every time measured as 0
};

// Runs `spec` to completion with P workers asking round-robin and reporting as `feedback` says.
// Checks that every size is in [1, remaining] (so the run ends, and the sizes sum to exactly N);
// returns the chunk count.
std::size_t run_to_completion(const std::string& spec, std::size_t total, int workers, Feedback feedback) {
    SCOPED_TRACE("spec=" + spec + " N=" + std::to_string(total) + " P=" + std::to_string(workers));
    const auto policy = wq::make_chunk_policy(spec, workers);
    std::deque<ChunkReport> pending;
    std::size_t remaining = total;
    std::size_t chunks = 0;
    for (int worker = 0; remaining > 0; worker = (worker + 1) % workers) {
        const std::size_t size = policy->next(request(total, remaining, workers, worker));
        EXPECT_GE(size, 1u);
        EXPECT_LE(size, remaining);
        if (size < 1 || size > remaining) {
            return chunks;  // stop instead of looping forever
        }
        remaining -= size;
        ++chunks;
        const double mean_s = 1e-3 * (1.0 + static_cast<double>(worker % 3));
        switch (feedback) {
            case Feedback::none:
                break;
            case Feedback::immediate:
                policy->record(report(worker, size, mean_s, 0.3 * mean_s));
                break;
            case Feedback::delayed:
                pending.push_back(report(worker, size, mean_s, 0.3 * mean_s));
                if (pending.size() > static_cast<std::size_t>(workers)) {
                    policy->record(pending.front());
                    pending.pop_front();
                }
                break;
            case Feedback::zero_time:
                policy->record(report(worker, size, 0.0, 0.0));
                break;
        }
    }
    return chunks;
}

std::string wf_spec(int workers) {
    std::string spec = "wf:";
    for (int i = 0; i < workers; ++i) {
        if (i > 0) {
            spec += ',';
        }
        spec += std::to_string(1 + i % 4);
    }
    return spec;
}

std::vector<std::string> every_spec(int workers) {
    return {"ss",  "fixed:1", "fixed:7", "fsc:1000", "mfsc",  "gss", "tss", "fac2", wf_spec(workers),
            "awf", "awf-b",   "awf-c",   "awf-d",    "awf-e", "af"};
}

// The message of the ConfigError that make_chunk_policy(spec, workers) throws, or "" if none.
std::string config_error(const std::string& spec, int workers) {
    try {
        (void)wq::make_chunk_policy(spec, workers);
    } catch (const wq::ConfigError& e) {
        return e.what();
    }
    return "";
}

// --- SS and FSC -----------------------------------------------------------------------------------------

TEST(SsTest, always_one_item) {
    EXPECT_EQ(wq::chunk::ss_chunk(), 1u);
    EXPECT_EQ(sizes_round_robin("ss", 5, 2), (std::vector<std::size_t>{1, 1, 1, 1, 1}));
}

TEST(FixedTest, k_items_then_the_rest) {
    EXPECT_EQ(wq::chunk::fixed_chunk(4, 10), 4u);
    EXPECT_EQ(wq::chunk::fixed_chunk(4, 3), 3u);
    EXPECT_EQ(sizes_round_robin("fixed:4", 10, 3), (std::vector<std::size_t>{4, 4, 2}));
    EXPECT_EQ(sizes_round_robin("fsc:4", 10, 3), (std::vector<std::size_t>{4, 4, 2}));
}

TEST(FscOptimalTest, kruskal_weiss_formula) {
    // (sqrt(2) * 1e6 * 1e-4 / (1e-3 * 16 * sqrt(ln 16)))^(2/3) = 5308.26^(2/3) = 304.30.
    EXPECT_EQ(wq::chunk::fsc_optimal_chunk(1'000'000, 16, 1e-4, 1e-3), 304u);
    // More overhead: larger chunks, as k grows with h^(2/3).
    EXPECT_GT(wq::chunk::fsc_optimal_chunk(1'000'000, 16, 1e-3, 1e-3), 304u * 4);
}

TEST(FscOptimalTest, degenerate_inputs_stay_in_one_to_fair_share) {
    EXPECT_EQ(wq::chunk::fsc_optimal_chunk(1000, 1, 1e-4, 1e-3), 1000u);  // ln 1 = 0
    EXPECT_EQ(wq::chunk::fsc_optimal_chunk(1000, 8, 1e-4, 0.0), 125u);    // no variance: static
    EXPECT_EQ(wq::chunk::fsc_optimal_chunk(1000, 8, 0.0, 1e-3), 1u);      // no overhead: finest
    EXPECT_EQ(wq::chunk::fsc_optimal_chunk(0, 8, 1e-4, 1e-3), 1u);
    EXPECT_EQ(wq::chunk::fsc_optimal_chunk(1'000'000'000'000, 4, 1.0, 1e-9), 250'000'000'000u);
}

// --- GSS ------------------------------------------------------------------------------------------------

TEST(GssTest, ceil_of_remaining_over_p) {
    // R = 100, 75, 56, 42, 31, 23, 17, 12, 9, 6, 4, 3, 2, 1.
    EXPECT_EQ(sizes_round_robin("gss", 100, 4),
              (std::vector<std::size_t>{25, 19, 14, 11, 8, 6, 5, 3, 3, 2, 1, 1, 1, 1}));
    EXPECT_EQ(wq::chunk::gss_chunk(1, 1000), 1u);
    EXPECT_EQ(wq::chunk::gss_chunk(7, 1), 7u);
}

// --- TSS ------------------------------------------------------------------------------------------------

TEST(TssTest, plan_for_n1000_p4) {
    const wq::chunk::TssPlan plan = wq::chunk::tss_plan(1000, 4);
    EXPECT_EQ(plan.first, 125u);  // ceil(1000 / 8)
    EXPECT_EQ(plan.last, 1u);
    EXPECT_EQ(plan.chunks, 16u);  // ceil(2000 / 126)
}

TEST(TssTest, truncated_linear_decrease) {
    // delta = 124/15 = 8.27; floor(125 - i * delta). The first 15 chunks cover exactly 1000.
    const std::vector<std::size_t> expected{125, 116, 108, 100, 91, 83, 75, 67, 58, 50, 42, 34, 25, 17, 9};
    EXPECT_EQ(sizes_round_robin("tss", 1000, 4), expected);
    const wq::chunk::TssPlan plan = wq::chunk::tss_plan(1000, 4);
    EXPECT_EQ(wq::chunk::tss_chunk(plan, 15), 1u);
    EXPECT_EQ(wq::chunk::tss_chunk(plan, 99), 1u);
}

TEST(TssTest, shortfall_of_truncation_continues_at_last_size) {
    // N = 6, P = 2: f = 2, n = 4, delta = 1/3: 2, 1.67, 1.33, 1 truncate to 2, 1, 1, 1 (= 5), then 1.
    EXPECT_EQ(sizes_round_robin("tss", 6, 2), (std::vector<std::size_t>{2, 1, 1, 1, 1}));
}

TEST(TssTest, small_cases) {
    EXPECT_EQ(sizes_round_robin("tss", 1, 1), (std::vector<std::size_t>{1}));
    EXPECT_EQ(sizes_round_robin("tss", 3, 1), (std::vector<std::size_t>{2, 1}));     // f = 2, n = 2
    EXPECT_EQ(sizes_round_robin("tss", 3, 8), (std::vector<std::size_t>{1, 1, 1}));  // P > N: f = l
}

// --- FAC2 -----------------------------------------------------------------------------------------------

TEST(Fac2Test, batches_halve_the_remaining_work) {
    // Batches start at R = 100, 50, 24, 12, 6, 2; each has P = 2 chunks of ceil(R / 4).
    EXPECT_EQ(sizes_round_robin("fac2", 100, 2),
              (std::vector<std::size_t>{25, 25, 13, 13, 6, 6, 3, 3, 2, 2, 1, 1}));
    EXPECT_EQ(wq::chunk::fac2_chunk(1000, 4), 125u);
    EXPECT_EQ(wq::chunk::fac2_chunk(3, 4), 1u);
}

TEST(Fac2Test, batch_holds_p_chunks_whoever_asks) {
    // Worker 0 asks for all four chunks of the first batch; the fifth request opens batch 2 (R = 500).
    wq::chunk::Fac2Policy policy;
    std::size_t remaining = 1000;
    for (int i = 0; i < 4; ++i) {
        const std::size_t size = policy.next(request(1000, remaining, 4, 0));
        EXPECT_EQ(size, 125u);
        remaining -= size;
    }
    EXPECT_EQ(policy.next(request(1000, remaining, 4, 3)), 63u);  // ceil(500 / 8)
}

TEST(Fac2Test, factoring_batches_report_batch_starts) {
    wq::chunk::FactoringBatches batches;
    const auto first = batches.take(100, 2);
    EXPECT_TRUE(first.batch_started);
    EXPECT_EQ(first.batch_remaining, 100u);
    const auto second = batches.take(75, 2);
    EXPECT_FALSE(second.batch_started);
    EXPECT_EQ(second.batch_remaining, 100u);
    const auto third = batches.take(50, 2);
    EXPECT_TRUE(third.batch_started);
    EXPECT_EQ(third.batch_remaining, 50u);
}

// --- WF -------------------------------------------------------------------------------------------------

TEST(WfTest, weights_normalised_to_p) {
    const std::vector<double> given{1.0, 3.0};
    EXPECT_EQ(wq::chunk::normalise_weights(given), (std::vector<double>{0.5, 1.5}));
    const std::vector<double> three{2.0, 2.0, 2.0};
    EXPECT_EQ(wq::chunk::normalise_weights(three), (std::vector<double>{1.0, 1.0, 1.0}));
}

TEST(WfTest, chunks_proportional_to_weights) {
    // Weights 1:3 -> 0.5, 1.5. Batch 1 (R = 100): ceil(0.5 * 25) = 13, ceil(1.5 * 25) = 38.
    // Batch 2 (R = 49): ceil(0.5 * 12.25) = 7, ceil(1.5 * 12.25) = 19.
    const std::vector<std::size_t> sizes = sizes_round_robin("wf:1,3", 100, 2);
    ASSERT_GE(sizes.size(), 4u);
    EXPECT_EQ(sizes[0], 13u);
    EXPECT_EQ(sizes[1], 38u);
    EXPECT_EQ(sizes[2], 7u);
    EXPECT_EQ(sizes[3], 19u);
    // Proportionality on a large batch, where rounding does not matter.
    EXPECT_EQ(wq::chunk::wf_chunk(0.5, 1'000'000, 2), 125'000u);
    EXPECT_EQ(wq::chunk::wf_chunk(1.5, 1'000'000, 2), 375'000u);
}

TEST(WfTest, equal_weights_are_fac2) {
    EXPECT_EQ(sizes_round_robin("wf:2,2,2", 1000, 3), sizes_round_robin("fac2", 1000, 3));
}

// --- AWF-B, AWF-C ---------------------------------------------------------------------------------------

TEST(AwfTest, performance_is_chunk_index_weighted_average) {
    // Chunk 1: 10 items in 1 s; chunk 2: 10 items in 3 s. pi = (1*1 + 2*3) / (1*10 + 2*10) = 7/30 s.
    wq::chunk::AwfRecord record;
    EXPECT_EQ(wq::chunk::awf_rate(record), 0.0);  // unknown
    record = wq::chunk::awf_add(record, 10, 1.0);
    record = wq::chunk::awf_add(record, 10, 3.0);
    EXPECT_EQ(record.chunks, 2u);
    EXPECT_DOUBLE_EQ(wq::chunk::awf_rate(record), 30.0 / 7.0);
}

TEST(AwfTest, zero_time_is_unknown_not_infinite) {
    const wq::chunk::AwfRecord record = wq::chunk::awf_add({}, 10, 0.0);
    EXPECT_EQ(wq::chunk::awf_rate(record), 0.0);
}

TEST(AwfTest, weights_from_rates_sum_to_p) {
    // Rates 1, 2, unknown -> the unknown counts at the mean 1.5: weights 3 * (1, 2, 1.5) / 4.5.
    const std::vector<double> rates{1.0, 2.0, 0.0};
    const std::vector<double> weights = wq::chunk::awf_weights(rates);
    ASSERT_EQ(weights.size(), 3u);
    EXPECT_DOUBLE_EQ(weights[0], 2.0 / 3.0);
    EXPECT_DOUBLE_EQ(weights[1], 4.0 / 3.0);
    EXPECT_DOUBLE_EQ(weights[2], 1.0);
    const std::vector<double> none{0.0, 0.0};
    EXPECT_EQ(wq::chunk::awf_weights(none), (std::vector<double>{1.0, 1.0}));
}

// Feeds `policy` (P = 2) reports in which worker 1 processes items twice as fast as worker 0.
void feed_twice_as_fast(ChunkPolicy& policy, int rounds) {
    for (int i = 0; i < rounds; ++i) {
        policy.record(report(0, 100, 2e-3, 0.0));
        policy.record(report(1, 100, 1e-3, 0.0));
    }
}

TEST(AwfTest, awf_c_gives_a_twice_as_fast_worker_twice_the_chunk) {
    wq::chunk::AwfPolicy policy(wq::chunk::AwfVariant::chunk, 2);
    const std::size_t total = 10'000'000;
    std::size_t remaining = total;
    remaining -= policy.next(request(total, remaining, 2, 0));
    remaining -= policy.next(request(total, remaining, 2, 1));
    feed_twice_as_fast(policy, 3);
    const std::size_t slow = policy.next(request(total, remaining, 2, 0));
    const std::size_t fast = policy.next(request(total, remaining, 2, 1));  // same R: compare sizes
    EXPECT_NEAR(static_cast<double>(fast) / static_cast<double>(slow), 2.0, 1e-3);
    EXPECT_NEAR(policy.weights()[0], 2.0 / 3.0, 1e-12);
    EXPECT_NEAR(policy.weights()[1], 4.0 / 3.0, 1e-12);
    // AWF-C: ceil(w * R / (2P)) with R the items remaining now.
    EXPECT_EQ(slow, static_cast<std::size_t>(std::ceil(2.0 / 3.0 * static_cast<double>(remaining) / 4.0)));
}

TEST(AwfTest, awf_b_updates_weights_only_when_a_batch_starts) {
    wq::chunk::AwfPolicy policy(wq::chunk::AwfVariant::batch, 2);
    const std::size_t total = 1'000'000;
    std::size_t remaining = total;
    // Batch 1 (R = 1e6): equal weights, 250000 each, even though a report arrives in between.
    const std::size_t a = policy.next(request(total, remaining, 2, 0));
    remaining -= a;
    feed_twice_as_fast(policy, 1);
    const std::size_t b = policy.next(request(total, remaining, 2, 1));
    remaining -= b;
    EXPECT_EQ(a, 250'000u);
    EXPECT_EQ(b, 250'000u);
    // Batch 2 (R = 500000): weights 2/3 and 4/3 from the reports.
    const std::size_t slow = policy.next(request(total, remaining, 2, 0));
    remaining -= slow;
    const std::size_t fast = policy.next(request(total, remaining, 2, 1));
    EXPECT_EQ(slow, 83'334u);   // ceil(2/3 * 500000 / 4)
    EXPECT_EQ(fast, 166'667u);  // ceil(4/3 * 500000 / 4)
}

TEST(AwfTest, weights_converge_towards_measured_rates) {
    // Workers of speeds 1 : 2 : 4 (per-item times 4, 2, 1 ms) in a simulated run.
    for (const wq::chunk::AwfVariant variant : {wq::chunk::AwfVariant::batch, wq::chunk::AwfVariant::chunk}) {
        wq::chunk::AwfPolicy policy(variant, 3);
        const std::size_t total = 1'000'000;
        std::size_t remaining = total;
        for (int worker = 0; remaining > 10'000; worker = (worker + 1) % 3) {
            const std::size_t size = policy.next(request(total, remaining, 3, worker));
            remaining -= size;
            policy.record(report(worker, size, 4e-3 / std::pow(2.0, worker), 0.0));
        }
        const std::vector<double>& w = policy.weights();
        EXPECT_NEAR(w[0], 3.0 / 7.0, 1e-9) << policy.name();
        EXPECT_NEAR(w[1], 6.0 / 7.0, 1e-9) << policy.name();
        EXPECT_NEAR(w[2], 12.0 / 7.0, 1e-9) << policy.name();
    }
}

// --- AWF-D, AWF-E ---------------------------------------------------------------------------------------

// A report of `items` items computed in `busy_s` that took `elapsed_s` from grant to report.
ChunkReport timed_report(int worker, std::size_t items, double busy_s, double elapsed_s) {
    ChunkReport r = report(worker, items, busy_s / static_cast<double>(items), 0.0);
    r.elapsed_s = elapsed_s;
    return r;
}

TEST(AwfTest, d_and_e_count_the_total_time_b_and_c_the_compute_time) {
    using wq::chunk::AwfVariant;
    const ChunkReport r = timed_report(0, 10, 1.0, 3.0);
    EXPECT_EQ(wq::chunk::awf_chunk_time_s(AwfVariant::batch, r), 1.0);
    EXPECT_EQ(wq::chunk::awf_chunk_time_s(AwfVariant::chunk, r), 1.0);
    EXPECT_EQ(wq::chunk::awf_chunk_time_s(AwfVariant::batch_elapsed, r), 3.0);
    EXPECT_EQ(wq::chunk::awf_chunk_time_s(AwfVariant::chunk_elapsed, r), 3.0);
    // Not measured (0), or shorter than the compute time (another clock): the compute time.
    EXPECT_EQ(wq::chunk::awf_chunk_time_s(AwfVariant::chunk_elapsed, timed_report(0, 10, 1.0, 0.0)), 1.0);
    EXPECT_EQ(wq::chunk::awf_chunk_time_s(AwfVariant::batch_elapsed, timed_report(0, 10, 1.0, 0.5)), 1.0);
}

TEST(AwfTest, awf_e_shrinks_the_chunks_of_a_worker_with_overhead) {
    // Both compute 100 items in 0.1 s; worker 1's chunks take 0.3 s in all (its messages are slow):
    // AWF-E's rates 1000 and 333.3 items/s give weights 1.5 and 0.5, AWF-C's stay 1 and 1.
    const std::size_t total = 1'000'000;
    for (const char* spec : {"awf-c", "awf-e"}) {
        const auto policy = wq::make_chunk_policy(spec, 2);
        std::size_t remaining = total;
        remaining -= policy->next(request(total, remaining, 2, 0));
        remaining -= policy->next(request(total, remaining, 2, 1));
        policy->record(timed_report(0, 100, 0.1, 0.1));
        policy->record(timed_report(1, 100, 0.1, 0.3));
        const std::size_t size0 = policy->next(request(total, remaining, 2, 0));
        const std::size_t size1 = policy->next(request(total, remaining, 2, 1));
        const double r = static_cast<double>(remaining);
        if (std::string(spec) == "awf-c") {
            EXPECT_EQ(size0, size1);
        } else {
            EXPECT_EQ(size0, static_cast<std::size_t>(std::ceil(1.5 * r / 4.0)));  // ceil(w R / (2P))
            EXPECT_EQ(size1, static_cast<std::size_t>(std::ceil(0.5 * r / 4.0)));
        }
    }
}

TEST(AwfTest, awf_d_updates_weights_only_when_a_batch_starts) {
    wq::chunk::AwfPolicy policy(wq::chunk::AwfVariant::batch_elapsed, 2);
    EXPECT_EQ(policy.name(), "awf-d");
    const std::size_t total = 1'000'000;
    std::size_t remaining = total;
    remaining -= policy.next(request(total, remaining, 2, 0));
    policy.record(timed_report(0, 100, 0.1, 0.1));
    policy.record(timed_report(1, 100, 0.1, 0.3));
    const std::size_t b = policy.next(request(total, remaining, 2, 1));  // still batch 1: weight 1
    remaining -= b;
    EXPECT_EQ(b, 250'000u);
    const std::size_t slow_in_batch_2 = policy.next(request(total, remaining, 2, 1));
    EXPECT_EQ(slow_in_batch_2, 62'500u);  // ceil(0.5 * 500000 / 4)
}

// --- AWF (weights carried between the time steps of a loop) --------------------------------------------

TEST(AwfTimeStepTest, steps_are_weighted_by_their_index) {
    // Step 1: worker 0 10 items in 1 s, worker 1 10 items in 2 s; step 2: both 10 items in 1 s.
    // pi_0 = (1*1 + 2*1) / (1*10 + 2*10) = 0.1 s, pi_1 = (1*2 + 2*1) / 30 = 2/15 s: rates 10 and 7.5,
    // weights 2 * (10, 7.5) / 17.5 = (8/7, 6/7).
    wq::chunk::AwfTimeSteps history;
    history.records.resize(2);
    history.step_time_s = {1.0, 2.0};
    history.step_items = {10.0, 10.0};
    wq::chunk::awf_end_step(history);
    history.step_time_s = {1.0, 1.0};
    history.step_items = {10.0, 10.0};
    wq::chunk::awf_end_step(history);
    EXPECT_EQ(history.steps, 2u);
    const std::vector<double> weights = wq::chunk::awf_step_weights(history);
    EXPECT_NEAR(weights[0], 8.0 / 7.0, 1e-12);
    EXPECT_NEAR(weights[1], 6.0 / 7.0, 1e-12);
    // An empty step is not a step.
    wq::chunk::awf_end_step(history);
    EXPECT_EQ(history.steps, 2u);
}

TEST(AwfTimeStepTest, first_step_is_fac2_and_weights_hold_within_a_step) {
    EXPECT_EQ(sizes_round_robin("awf", 12'345, 7), sizes_round_robin("fac2", 12'345, 7));
    // Reports within the step do not move its weights.
    wq::chunk::AwfTimeStepPolicy policy(2);
    const std::size_t total = 100'000;
    std::size_t remaining = total;
    remaining -= policy.next(request(total, remaining, 2, 0));
    feed_twice_as_fast(policy, 5);
    EXPECT_EQ(policy.next(request(total, remaining, 2, 1)), 25'000u);
    EXPECT_EQ(policy.weights(), (std::vector<double>{1.0, 1.0}));
}

TEST(AwfTimeStepTest, the_next_call_of_the_loop_uses_the_weights_of_this_one) {
    // Call 1 of the loop: worker 1 twice as fast. Call 2: weights 2/3 and 4/3, so the chunks of
    // weighted factoring with weights 1 : 2, whatever call 2 reports.
    wq::LoopHistory loop;
    const std::size_t total = 10'000;
    {
        const auto step1 = wq::make_chunk_policy("awf", 2);
        step1->attach(loop);
        EXPECT_EQ(sizes_round_robin(*step1, total, 2), sizes_round_robin("fac2", total, 2));
        feed_twice_as_fast(*step1, 4);
    }
    const auto step2 = wq::make_chunk_policy("awf", 2);
    step2->attach(loop);
    EXPECT_EQ(loop.awf.steps, 1u);
    const auto& weights = dynamic_cast<wq::chunk::AwfTimeStepPolicy&>(*step2).weights();
    EXPECT_NEAR(weights[0], 2.0 / 3.0, 1e-12);
    EXPECT_NEAR(weights[1], 4.0 / 3.0, 1e-12);
    EXPECT_EQ(sizes_round_robin(*step2, total, 2), sizes_round_robin("wf:1,2", total, 2));
}

TEST(AwfTimeStepTest, a_loop_history_of_another_worker_count_starts_afresh) {
    wq::LoopHistory loop;
    {
        const auto step1 = wq::make_chunk_policy("awf", 2);
        step1->attach(loop);
        feed_twice_as_fast(*step1, 2);
    }
    const auto other = wq::make_chunk_policy("awf", 3);
    other->attach(loop);
    EXPECT_EQ(loop.awf.steps, 0u);
    EXPECT_EQ(sizes_round_robin(*other, 5000, 3), sizes_round_robin("fac2", 5000, 3));
}

// --- mFSC -----------------------------------------------------------------------------------------------

TEST(MfscTest, formula_on_hand_computed_cases) {
    // k = round(T ln 2 / ln T), T = ceil(N / P).
    EXPECT_EQ(wq::chunk::mfsc_chunk(1000, 4), 31u);         // T = 250: 173.29 / 5.5215 = 31.38
    EXPECT_EQ(wq::chunk::mfsc_chunk(1'000'000, 8), 7383u);  // T = 125000: 86643.4 / 11.7361 = 7382.6
    EXPECT_EQ(wq::chunk::mfsc_chunk(100, 1), 15u);          // T = 100: 69.31 / 4.6052 = 15.05
    EXPECT_EQ(wq::chunk::mfsc_chunk(10, 4), 2u);            // T = 3: 2.079 / 1.0986 = 1.89
    EXPECT_EQ(wq::chunk::mfsc_chunk(8, 4), 2u);             // T = 2: exactly 2
    EXPECT_EQ(wq::chunk::mfsc_chunk(3, 4), 1u);             // T = 1
    EXPECT_EQ(wq::chunk::mfsc_chunk(0, 4), 1u);
}

TEST(MfscTest, takes_about_as_many_chunks_as_fac2) {
    for (const std::size_t total : {10'000, 1'000'000}) {
        for (const int workers : {2, 8, 64}) {
            const double mfsc =
                static_cast<double>(run_to_completion("mfsc", total, workers, Feedback::none));
            const double fac2 =
                static_cast<double>(run_to_completion("fac2", total, workers, Feedback::none));
            EXPECT_NEAR(mfsc / fac2, 1.0, 0.25) << "N=" << total << " P=" << workers;
        }
    }
}

TEST(MfscTest, every_chunk_but_the_last_is_k) {
    const std::vector<std::size_t> sizes = sizes_round_robin("mfsc", 1000, 4);
    ASSERT_EQ(sizes.size(), 33u);  // 32 chunks of 31, then 8
    for (std::size_t i = 0; i + 1 < sizes.size(); ++i) {
        EXPECT_EQ(sizes[i], 31u);
    }
    EXPECT_EQ(sizes.back(), 8u);
}

// --- AF -------------------------------------------------------------------------------------------------

TEST(AfTest, formula_on_a_hand_computed_case) {
    // mu = (1, 2), sigma^2 = (1, 2), R = 100: D = 1/1 + 2/2 = 2, E = 1 / (1 + 1/2) = 2/3,
    // D + 2ER - sqrt(D^2 + 4DER) = 2 + 133.333 - sqrt(537.333) = 112.1529; / (2 mu_i).
    const std::vector<double> mean{1.0, 2.0};
    const std::vector<double> variance{1.0, 2.0};
    EXPECT_NEAR(wq::chunk::af_chunk_size(mean, variance, 0, 100.0), 56.0764409, 1e-6);
    EXPECT_NEAR(wq::chunk::af_chunk_size(mean, variance, 1, 100.0), 28.0382204, 1e-6);
    EXPECT_EQ(wq::chunk::af_chunk(mean, variance, 0, 100), 57u);
    EXPECT_EQ(wq::chunk::af_chunk(mean, variance, 1, 100), 29u);
}

TEST(AfTest, formula_with_an_exact_square_root) {
    // mu = (2, 2), sigma^2 = (1, 1), R = 20: D = 1, E = 1, sqrt(1 + 80) = 9: (1 + 40 - 9) / 4 = 8.
    const std::vector<double> mean{2.0, 2.0};
    const std::vector<double> variance{1.0, 1.0};
    EXPECT_DOUBLE_EQ(wq::chunk::af_chunk_size(mean, variance, 0, 20.0), 8.0);
    EXPECT_EQ(wq::chunk::af_chunk(mean, variance, 1, 20), 8u);
}

TEST(AfTest, no_variance_is_speed_weighted_gss) {
    // D = 0: chunk = E R / mu_i; equal speeds give R / P.
    const std::vector<double> mean{1e-3, 1e-3, 1e-3, 1e-3};
    const std::vector<double> variance{0.0, 0.0, 0.0, 0.0};
    EXPECT_DOUBLE_EQ(wq::chunk::af_chunk_size(mean, variance, 2, 1000.0), 250.0);
}

TEST(AfTest, stable_form_agrees_with_the_published_one_and_survives_huge_r) {
    const std::vector<double> mean{1e-3, 3e-3, 2e-3};
    const std::vector<double> variance{1e-8, 4e-7, 2.5e-7};
    for (const double r : {10.0, 1e3, 1e6}) {
        double d = 0.0;
        double inverse_e = 0.0;
        for (std::size_t j = 0; j < mean.size(); ++j) {
            d += variance[j] / mean[j];
            inverse_e += 1.0 / mean[j];
        }
        const double e = 1.0 / inverse_e;
        const double published = (d + 2.0 * e * r - std::sqrt(d * d + 4.0 * d * e * r)) / (2.0 * mean[1]);
        EXPECT_NEAR(wq::chunk::af_chunk_size(mean, variance, 1, r), published, 1e-9 * r);
    }
    const double huge = wq::chunk::af_chunk_size(mean, variance, 0, 1e12);
    EXPECT_TRUE(std::isfinite(huge));
    EXPECT_GT(huge, 0.0);
    EXPECT_LT(huge, 1e12);
}

TEST(AfTest, statistics_accumulate_across_chunks) {
    // Items of 1 s and 3 s in two chunks: mean 2, sample variance ((1-2)^2 + (3-2)^2) / 1 = 2.
    wq::chunk::AfRecord record;
    EXPECT_FALSE(wq::chunk::af_measured(record));
    record = wq::chunk::af_add(record, 1, 1.0, 1.0);
    EXPECT_FALSE(wq::chunk::af_measured(record));  // one item: no variance yet
    record = wq::chunk::af_add(record, 1, 3.0, 9.0);
    EXPECT_DOUBLE_EQ(wq::chunk::af_mean_s(record), 2.0);
    EXPECT_DOUBLE_EQ(wq::chunk::af_variance_s2(record), 2.0);
    EXPECT_TRUE(wq::chunk::af_measured(record));
}

TEST(AfTest, falls_back_to_fac2_before_measurements) {
    wq::chunk::AfPolicy policy(4);
    const std::size_t total = 1000;
    std::size_t remaining = total;
    // No reports: the first batch of FAC2, ceil(1000 / 8) = 125 each.
    for (int worker = 0; worker < 4; ++worker) {
        const std::size_t size = policy.next(request(total, remaining, 4, worker));
        EXPECT_EQ(size, 125u);
        remaining -= size;
    }
    // Reports with zero variance do not count as measured: still FAC2 (second batch, R = 500).
    policy.record(report(0, 125, 1e-3, 0.0));
    EXPECT_EQ(policy.next(request(total, remaining, 4, 0)), 63u);
}

TEST(AfTest, uses_the_formula_once_measured) {
    // Both workers measured (mu = 1 and 2 ms): the policy must agree with af_chunk() on their statistics.
    wq::chunk::AfPolicy policy(2);
    const std::size_t total = 100'000;
    std::size_t remaining = total;
    remaining -= policy.next(request(total, remaining, 2, 0));
    remaining -= policy.next(request(total, remaining, 2, 1));
    const ChunkReport r0 = report(0, 1000, 1e-3, 1e-4);
    const ChunkReport r1 = report(1, 1000, 2e-3, 3e-4);
    policy.record(r0);
    policy.record(r1);
    const wq::chunk::AfRecord s0 = wq::chunk::af_add({}, r0.items, r0.busy_s, r0.sum_sq_item_s);
    const wq::chunk::AfRecord s1 = wq::chunk::af_add({}, r1.items, r1.busy_s, r1.sum_sq_item_s);
    // The sample variance of n items reported with population sd s is s^2 n / (n - 1).
    EXPECT_NEAR(wq::chunk::af_variance_s2(s1), 9e-8 * 1000.0 / 999.0, 1e-18);
    const std::vector<double> mean{wq::chunk::af_mean_s(s0), wq::chunk::af_mean_s(s1)};
    const std::vector<double> variance{wq::chunk::af_variance_s2(s0), wq::chunk::af_variance_s2(s1)};
    const std::size_t expected0 = wq::chunk::af_chunk(mean, variance, 0, remaining);
    const std::size_t expected1 = wq::chunk::af_chunk(mean, variance, 1, remaining);
    EXPECT_EQ(policy.next(request(total, remaining, 2, 0)), expected0);
    EXPECT_EQ(policy.next(request(total, remaining, 2, 1)), expected1);
    EXPECT_GT(expected0, expected1);  // the faster worker gets more
}

TEST(AfTest, unmeasured_workers_count_at_the_mean_of_the_measured) {
    wq::chunk::AfPolicy policy(3);
    const std::size_t total = 100'000;
    std::size_t remaining = total;
    remaining -= policy.next(request(total, remaining, 3, 0));
    const ChunkReport r0 = report(0, 1000, 1e-3, 1e-4);
    policy.record(r0);
    const wq::chunk::AfRecord s0 = wq::chunk::af_add({}, r0.items, r0.busy_s, r0.sum_sq_item_s);
    const std::vector<double> mean(3, wq::chunk::af_mean_s(s0));
    const std::vector<double> variance(3, wq::chunk::af_variance_s2(s0));
    EXPECT_EQ(policy.next(request(total, remaining, 3, 0)),
              wq::chunk::af_chunk(mean, variance, 0, remaining));
    // Worker 1 has not reported: the FAC2 fallback (first batch, R = 100000).
    EXPECT_EQ(policy.next(request(total, remaining, 3, 1)), 16'667u);
}

// --- Every policy: runs end exactly at N ----------------------------------------------------------------

// Runs `spec` (for "wf": one weight per worker) over many (N, P), P > N included.
void check_every_size(const std::string& spec, Feedback feedback) {
    for (const std::size_t total : {1, 2, 3, 5, 7, 10, 31, 100, 1000, 4097, 65'536}) {
        for (const int workers : {1, 2, 3, 4, 7, 13, 64, 1000}) {
            run_to_completion(spec == "wf" ? wf_spec(workers) : spec, total, workers, feedback);
        }
    }
}

TEST(ChunkPolicyRunTest, ss_sums_to_n) { check_every_size("ss", Feedback::none); }
TEST(ChunkPolicyRunTest, fixed_sums_to_n) {
    for (const char* spec : {"fixed:1", "fixed:7", "fsc:1000"}) {
        check_every_size(spec, Feedback::none);
    }
}
TEST(ChunkPolicyRunTest, gss_sums_to_n) { check_every_size("gss", Feedback::none); }
TEST(ChunkPolicyRunTest, tss_sums_to_n) { check_every_size("tss", Feedback::none); }
TEST(ChunkPolicyRunTest, fac2_sums_to_n) { check_every_size("fac2", Feedback::none); }
TEST(ChunkPolicyRunTest, wf_sums_to_n) { check_every_size("wf", Feedback::none); }
TEST(ChunkPolicyRunTest, awf_b_sums_to_n) { check_every_size("awf-b", Feedback::immediate); }
TEST(ChunkPolicyRunTest, awf_c_sums_to_n) { check_every_size("awf-c", Feedback::immediate); }
TEST(ChunkPolicyRunTest, af_sums_to_n) { check_every_size("af", Feedback::immediate); }
TEST(ChunkPolicyRunTest, mfsc_sums_to_n) { check_every_size("mfsc", Feedback::none); }
TEST(ChunkPolicyRunTest, awf_sums_to_n) { check_every_size("awf", Feedback::immediate); }
TEST(ChunkPolicyRunTest, awf_d_sums_to_n) { check_every_size("awf-d", Feedback::immediate); }
TEST(ChunkPolicyRunTest, awf_e_sums_to_n) { check_every_size("awf-e", Feedback::immediate); }
TEST(ChunkPolicyRunTest, adaptive_sum_to_n_with_delayed_reports) {
    for (const char* name : {"awf", "awf-b", "awf-c", "awf-d", "awf-e", "af"}) {
        check_every_size(name, Feedback::delayed);
    }
}
TEST(ChunkPolicyRunTest, adaptive_sum_to_n_with_zero_time_reports) {
    for (const char* name : {"awf", "awf-b", "awf-c", "awf-d", "awf-e", "af"}) {
        check_every_size(name, Feedback::zero_time);
    }
}
TEST(ChunkPolicyRunTest, adaptive_without_reports_fall_back_to_factoring) {
    // With all weights 1, AWF-B and AF are FAC2; AWF-C takes ceil(R / (2P)) of the current R each time.
    for (const char* spec : {"awf-b", "af"}) {
        EXPECT_EQ(sizes_round_robin(spec, 12'345, 7), sizes_round_robin("fac2", 12'345, 7)) << spec;
    }
    std::vector<std::size_t> expected;
    for (std::size_t remaining = 12'345; remaining > 0;) {
        expected.push_back(wq::chunk::ceil_div(remaining, 14));
        remaining -= expected.back();
    }
    EXPECT_EQ(sizes_round_robin("awf-c", 12'345, 7), expected);
}

TEST(ChunkPolicyRunTest, huge_n_takes_few_chunks) {
    const std::size_t total = 1'000'000'000'000;  // 1e12
    for (const char* spec :
         {"mfsc", "gss", "tss", "fac2", "wf:1,2,3,4", "awf", "awf-b", "awf-c", "awf-d", "awf-e", "af"}) {
        const std::size_t chunks = run_to_completion(spec, total, 4, Feedback::immediate);
        EXPECT_LT(chunks, 1000u) << spec;
    }
    EXPECT_LT(run_to_completion("fixed:100000000000", total, 4, Feedback::none), 11u);
    // SS: only the first requests, each 1 item.
    wq::chunk::SsPolicy ss;
    EXPECT_EQ(ss.next(request(total, total, 4, 0)), 1u);
    EXPECT_EQ(ss.next(request(total, total - 1, 4, 1)), 1u);
}

TEST(ChunkPolicyRunTest, fac2_chunk_count_is_p_log_n) {
    // 1e6 items, 8 workers: batches halve the work, about log2(1e6 / 8) = 17 batches of 8 chunks.
    const std::size_t chunks = run_to_completion("fac2", 1'000'000, 8, Feedback::none);
    EXPECT_GE(chunks, 8u * 15u);
    EXPECT_LE(chunks, 8u * 20u);
}

TEST(ChunkPolicyRunTest, a_new_run_starts_afresh) {
    for (const std::string spec :
         {"tss", "fac2", "wf:1,2,3", "awf", "awf-b", "awf-c", "awf-d", "awf-e", "af"}) {
        const auto policy = wq::make_chunk_policy(spec, 3);
        const std::vector<std::size_t> first = sizes_round_robin(*policy, 5000, 3);
        policy->record(report(1, 100, 1e-3, 1e-4));  // a stray report must not leak into the next run
        EXPECT_EQ(sizes_round_robin(*policy, 5000, 3), first) << spec;
    }
}

// --- Specifications -------------------------------------------------------------------------------------

TEST(ChunkPolicySpecTest, accepted_forms_and_canonical_names) {
    EXPECT_EQ(wq::make_chunk_policy("ss", 2)->name(), "ss");
    EXPECT_EQ(wq::make_chunk_policy("fixed:4", 2)->name(), "fixed:4");
    EXPECT_EQ(wq::make_chunk_policy("fsc:4", 2)->name(), "fixed:4");
    EXPECT_EQ(wq::make_chunk_policy("fixed:18446744073709551615", 2)->name(), "fixed:18446744073709551615");
    EXPECT_EQ(wq::make_chunk_policy("gss", 2)->name(), "gss");
    EXPECT_EQ(wq::make_chunk_policy("tss", 2)->name(), "tss");
    EXPECT_EQ(wq::make_chunk_policy("fac2", 2)->name(), "fac2");
    EXPECT_EQ(wq::make_chunk_policy("wf:1,2", 2)->name(), "wf:1,2");
    EXPECT_EQ(wq::make_chunk_policy("wf:0.5,1.25,3e2", 3)->name(), "wf:0.5,1.25,300");
    EXPECT_EQ(wq::make_chunk_policy("wf:7", 1)->name(), "wf:7");
    EXPECT_EQ(wq::make_chunk_policy("awf-b", 2)->name(), "awf-b");
    EXPECT_EQ(wq::make_chunk_policy("awf-c", 2)->name(), "awf-c");
    EXPECT_EQ(wq::make_chunk_policy("af", 2)->name(), "af");
    EXPECT_EQ(wq::make_chunk_policy("mfsc", 2)->name(), "mfsc");
    EXPECT_EQ(wq::make_chunk_policy("awf", 2)->name(), "awf");
    EXPECT_EQ(wq::make_chunk_policy("awf-d", 2)->name(), "awf-d");
    EXPECT_EQ(wq::make_chunk_policy("awf-e", 2)->name(), "awf-e");
}

TEST(ChunkPolicySpecTest, names_round_trip) {
    for (const std::string& spec : every_spec(5)) {
        const std::string name = wq::make_chunk_policy(spec, 5)->name();
        EXPECT_EQ(wq::make_chunk_policy(name, 5)->name(), name) << spec;
    }
}

TEST(ChunkPolicySpecTest, default_and_listed_names_are_accepted) {
    EXPECT_EQ(wq::make_chunk_policy(wq::default_chunk_policy, 4)->name(), wq::default_chunk_policy);
    const std::vector<std::string> names = wq::chunk_policy_names();
    for (const char* expected : {"ss", "fixed:K", "mfsc", "gss", "tss", "fac2", "wf:W0,W1,...", "awf",
                                 "awf-b", "awf-c", "awf-d", "awf-e", "af"}) {
        EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected;
    }
}

TEST(ChunkPolicySpecTest, malformed_specs_throw_naming_the_spec) {
    for (const std::string spec : {"fixed:",   "fixed:x",  "fixed:-1",
                                   "fixed:+4", "fixed:4x", "fixed: 4",
                                   "fixed:0",  "fixed",    "fixed:99999999999999999999",
                                   "fsc:",     "wf:1,,2",  "wf:0,1",
                                   "wf:-1,2",  "wf:1,2,",  "wf:,1,2",
                                   "wf:inf,1", "wf:nan,1", "wf:1x,2",
                                   "wf",       "wf:",      "gss:3",
                                   "ss:1",     "tss:",     "fac2:2",
                                   "awf-b:1",  "af:x",     "bogus",
                                   "",         "GSS",      " gss",
                                   "gss ",     "awf-",     ":",
                                   "mfsc:4",   "awf:1",    "awf-e:2",
                                   "awf-f"}) {
        const std::string message = config_error(spec, 2);
        EXPECT_NE(message, "") << "accepted '" << spec << "'";
        EXPECT_NE(message.find("'" + spec + "'"), std::string::npos) << message;
    }
}

TEST(ChunkPolicySpecTest, messages_say_what_is_wrong) {
    EXPECT_EQ(config_error("fixed:0", 2), "chunk policy 'fixed:0': K must be a positive integer");
    EXPECT_EQ(config_error("wf:1,2", 3), "chunk policy 'wf:1,2': 2 weights given for 3 workers");
    EXPECT_EQ(config_error("wf:1", 2), "chunk policy 'wf:1': 1 weight given for 2 workers");
    EXPECT_EQ(config_error("wf:0,1", 2),
              "chunk policy 'wf:0,1': weight 1 ('0') is not a positive finite number");
    EXPECT_EQ(config_error("gss:3", 2), "chunk policy 'gss:3': 'gss' takes no parameter");
    EXPECT_EQ(config_error("bogus", 2),
              "unknown chunk policy 'bogus' (expected one of: ss, fixed:K, mfsc, gss, tss, fac2, "
              "wf:W0,W1,..., awf, "
              "awf-b, awf-c, awf-d, awf-e, af)");
    EXPECT_NE(config_error("fac2", 0), "");  // no workers
}

}  // namespace
