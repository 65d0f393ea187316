// Strategy "auto"'s chooser (wq/sim_choose.hpp): each candidate simulated in wq::sim on the problem's
// costs and rank speeds, within a time budget, the shortest predicted makespan chosen. The same
// strategy code runs in the simulation as in the run it predicts; what differs is listed in
// docs/STRATEGIES.md, "Strategy auto" (the coordinator inline, the default cluster's network).

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

#include <wq/chunk/mfsc.hpp>
#include <wq/chunk_policy.hpp>
#include <wq/run.hpp>
#include <wq/sim_choose.hpp>

namespace wq::sim {

namespace {

std::string master_worker() { return std::string(strategy_name(StrategyKind::master_worker)); }

std::string describe(const Candidate& c) {
    return c.chunk.empty() ? c.strategy : c.strategy + " with " + c.chunk;
}

std::string seconds(double s) {
    std::array<char, 32> text{};
    std::snprintf(text.data(), text.size(), "%.4g s", s);
    return text.data();
}

double thread_cpu_s() {
    timespec now{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
    return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
}

std::string percent(double fraction) {
    std::array<char, 32> text{};
    std::snprintf(text.data(), text.size(), "%.3g %%", 100.0 * fraction);
    return text.data();
}

// About how many events (body calls and messages) a candidate's simulation handles: what its
// simulation costs is roughly proportional. Rank 0's coordinator runs inline, so rank 0 calls a
// range body once per item.
double events(const AutoProblem& problem, const Candidate& c) {
    const auto n = static_cast<double>(problem.items);
    const auto p = static_cast<double>(problem.ranks);
    const double rank0 = n / p;
    if (c.strategy == strategy_name(StrategyKind::static_block))
        return rank0 + p;
    if (c.strategy != master_worker() || c.chunk == "ss")
        return rank0 + n;  // one item per call, or per chunk
    if (c.chunk == "mfsc") {
        const auto k = static_cast<double>(chunk::mfsc_chunk(problem.items, problem.ranks));
        return rank0 + n / k;
    }
    return rank0 + 4.0 * p * (std::log2(std::max(2.0, n / p)) + 1.0);  // factoring-like: O(P log N/P)
}

}  // namespace

std::vector<Candidate> auto_candidates(const AutoProblem& problem) {
    std::vector<Candidate> candidates;
    const std::string fallback_chunk = problem.options.chunk.name();
    candidates.push_back({master_worker(), fallback_chunk});
    std::vector<std::string> policies{"awf-c", "awf-b", "awf-d", "awf-e", "af",
                                      "fac2",  "gss",   "tss",   "mfsc",  "ss"};
    const bool unequal = std::any_of(problem.rank_speeds.begin(), problem.rank_speeds.end(), [&](double s) {
        return std::abs(s - problem.rank_speeds.front()) > 1e-3 * problem.rank_speeds.front();
    });
    if (unequal) {
        std::string wf = "wf:";
        for (std::size_t r = 0; r < problem.rank_speeds.size(); ++r) {
            std::array<char, 32> weight{};
            std::snprintf(weight.data(), weight.size(), "%s%.4g", r == 0 ? "" : ",", problem.rank_speeds[r]);
            wf += weight.data();
        }
        policies.push_back(wf);
    }
    for (const std::string& policy : policies)
        if (policy != fallback_chunk)
            candidates.push_back({master_worker(), policy});
    // Groups of workers exist only for master_worker: with Options::group_size the others are out.
    if (problem.options.group_size <= 1) {
        for (const StrategyKind kind :
             {StrategyKind::static_block, StrategyKind::static_cyclic, StrategyKind::random,
              StrategyKind::work_stealing, StrategyKind::adaptive})
            candidates.push_back({std::string(strategy_name(kind)), ""});
    }
    // The default first (it wins ties), the rest from the cheapest to simulate.
    std::stable_sort(candidates.begin() + 1, candidates.end(), [&](const Candidate& a, const Candidate& b) {
        return events(problem, a) < events(problem, b);
    });
    return candidates;
}

double simulate_candidate(const AutoProblem& problem, const Candidate& candidate, const Config& machine) {
    std::vector<double> prefix(problem.items + 1, 0.0);
    for (std::size_t i = 0; i < problem.items; ++i)
        prefix[i + 1] = prefix[i] + std::max(0.0, problem.item_s[i]);
    Options options = problem.options;
    options.strategy = candidate.strategy;
    if (!candidate.chunk.empty())
        options.chunk = candidate.chunk;
    options.loop = nullptr;
    options.trace = false;
    options.record_costs = false;
    options.journal.clear();
    options.resume = false;
    options.on_progress = nullptr;
    options.retries = 0;
    if (options.coordinator != CoordinatorMode::dedicated)
        options.coordinator = CoordinatorMode::automatic;  // inline: a simulated rank has one thread
    if (candidate.strategy != master_worker())
        options.group_size = 0;
    if (candidate.strategy == strategy_name(StrategyKind::static_block)) {
        // Its grain only streams results; one call per block keeps the simulation short.
        options.grain =
            std::max<std::size_t>(options.grain, problem.items / static_cast<std::size_t>(problem.ranks) + 1);
    }
    Config config = machine;
    config.host_speeds = problem.rank_speeds;
    const double slowest = *std::min_element(problem.rank_speeds.begin(), problem.rank_speeds.end());
    config.time_limit_s = 100.0 * prefix.back() / slowest + 60.0;
    const auto result_bytes =
        static_cast<std::size_t>(std::llround(std::max(0.0, problem.result_bytes_per_item)));
    const auto work = [&](Range range) {
        compute(std::max(0.0, prefix[range.end()] - prefix[range.first]));
    };
    const Result result = run(config, problem.ranks, [&](Transport& transport, int /*rank*/) {
        if (result_bytes == 0) {
            (void)wq::for_each(transport, problem.items, work, options);
            return;
        }
        // As the run: each item's result to rank 0 (its bytes, nothing kept), copies where
        // Options::reissue makes them.
        (void)wq::map_to(
            transport, problem.items,
            [&](Range range) {
                work(range);
                return std::vector<std::vector<std::byte>>(range.count, std::vector<std::byte>(result_bytes));
            },
            [](std::size_t, std::vector<std::byte>&&) {}, options);
    });
    return result.makespan_s;
}

AutoChoice choose_strategy(const AutoProblem& problem, const Config& machine) {
    // The budget is counted in this thread's CPU time (SimGrid's actors run on it): on a loaded
    // machine the wall clock also counts the time the scheduler gives to others, which would stretch
    // the run itself as much and must not cut the choice short.
    const double start_cpu_s = thread_cpu_s();
    const auto start = std::chrono::steady_clock::now();
    const auto spent_s = [&] {
        return thread_cpu_s() - start_cpu_s;
    };
    const auto wall_s = [&] {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    };
    const std::vector<Candidate> candidates = auto_candidates(problem);
    const double ideal_s = std::accumulate(problem.item_s.begin(), problem.item_s.end(), 0.0) /
                           std::accumulate(problem.rank_speeds.begin(), problem.rank_speeds.end(), 0.0);

    AutoChoice choice;
    // What a simulation costs: a setup (SimGrid's engine, the platform, the actors: milliseconds,
    // more on a loaded machine) measured by simulating no items, then a rate per event: a guess for
    // the first candidate, then the slowest rate seen.
    double per_event_s = 8e-6;
    double setup_s = 2e-3 + 2e-5 * static_cast<double>(problem.ranks);
    if (setup_s <= problem.budget_s) {
        AutoProblem empty = problem;
        empty.items = 0;
        empty.item_s.clear();
        const double begin = thread_cpu_s();
        try {
            (void)simulate_candidate(empty, candidates.front(), machine);
            setup_s = thread_cpu_s() - begin;
        } catch (const std::exception&) {
            // the candidates' own simulations will say what is wrong
        }
    }
    std::size_t best = candidates.size();
    std::size_t simulated = 0;
    std::size_t over_budget = 0;
    double default_needs_s = 0.0;  // what simulating the default would have taken in all
    for (std::size_t k = 0; k < candidates.size(); ++k) {
        const Candidate& c = candidates[k];
        CandidatePrediction prediction{c.strategy, c.chunk, std::numeric_limits<double>::quiet_NaN(), ""};
        // With a margin of 2: simulations of a few milliseconds vary that much from one to the next.
        const double predicted_cost_s = 2.0 * (setup_s + per_event_s * events(problem, c));
        if (k == 0)
            default_needs_s = spent_s() + predicted_cost_s;
        // The others are measured against the default: without it, none is simulated.
        const bool without_default = k > 0 && std::isnan(choice.candidates.front().predicted_makespan_s);
        if (without_default || spent_s() + predicted_cost_s > problem.budget_s) {
            prediction.note =
                "not simulated: about " + seconds(predicted_cost_s) + " of simulation, over the budget";
            ++over_budget;
        } else {
            const double begin = thread_cpu_s();
            try {
                prediction.predicted_makespan_s = simulate_candidate(problem, c, machine);
                ++simulated;
            } catch (const std::exception& e) {
                prediction.note = std::string("simulation failed: ") + e.what();
            }
            const double took_s = thread_cpu_s() - begin;
            per_event_s = std::max(per_event_s, std::max(0.0, took_s - setup_s) / events(problem, c));
            if (!std::isnan(prediction.predicted_makespan_s) &&
                (best == candidates.size() ||
                 prediction.predicted_makespan_s < choice.candidates[best].predicted_makespan_s))
                best = k;
        }
        choice.candidates.push_back(std::move(prediction));
    }

    const Candidate& fallback = candidates.front();
    if (best == candidates.size()) {
        choice.strategy = fallback.strategy;
        choice.chunk = fallback.chunk;
        choice.why = "strategy auto skipped the simulation: " +
                     (simulated == 0 && over_budget > 0
                          ? "simulating the default would take about " + seconds(default_needs_s) +
                                " of CPU, over the budget of " + seconds(problem.budget_s) + " (" +
                                percent(problem.options.auto_budget) + " of the predicted " +
                                seconds(ideal_s) + " run)"
                          : std::string("every simulation failed (") + choice.candidates.front().note + ")") +
                     "; using the default, " + describe(fallback);
        return choice;
    }
    const Candidate& chosen = candidates[best];
    choice.strategy = chosen.strategy;
    choice.chunk = chosen.chunk;
    const double best_s = choice.candidates[best].predicted_makespan_s;
    std::string why = "strategy auto chose " + describe(chosen) + ": predicted " + seconds(best_s);
    const double default_s = choice.candidates.front().predicted_makespan_s;
    if (best != 0 && !std::isnan(default_s)) {
        std::array<char, 64> gain{};
        std::snprintf(gain.data(), gain.size(), " (%.1f %% longer)", 100.0 * (default_s / best_s - 1.0));
        why += ", the default " + describe(fallback) + " " + seconds(default_s) + gain.data();
    } else if (best == 0) {
        why += ", no candidate shorter";
    }
    why += "; " + std::to_string(simulated) + " of " + std::to_string(candidates.size()) +
           " candidates simulated in " + seconds(spent_s()) + " of CPU (" + seconds(wall_s()) +
           " wall; budget " + seconds(problem.budget_s) + ")";
    if (over_budget > 0)
        why += ", " + std::to_string(over_budget) + " left out over the budget";
    choice.why = why;
    return choice;
}

void enable_auto_strategy() {
    set_strategy_chooser([](const AutoProblem& problem) { return choose_strategy(problem); });
}

}  // namespace wq::sim
