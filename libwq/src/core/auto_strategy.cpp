// Strategy "auto" (wq/auto_strategy.hpp): rank 0 turns the loop's cost map into a problem for the
// installed chooser, which simulates the candidates; every rank then runs with the choice. The
// simulator itself is wq::sim's (src/sim/choose.cpp), installed by wq::sim::enable_auto_strategy(),
// so that libwq builds and runs without SimGrid: there "auto" is the default, with a warning.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <mutex>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

#include <wq/auto_strategy.hpp>
#include <wq/detail/auto_run.hpp>
#include <wq/detail/clock.hpp>
#include <wq/error.hpp>
#include <wq/loop.hpp>

namespace wq {

namespace {

std::mutex& chooser_mutex() {
    static std::mutex mutex;
    return mutex;
}

StrategyChooser& chooser_slot() {
    static StrategyChooser chooser;
    return chooser;
}

StrategyChooser installed_chooser() {
    const std::lock_guard lock(chooser_mutex());
    return chooser_slot();
}

}  // namespace

void set_strategy_chooser(StrategyChooser chooser) {
    const std::lock_guard lock(chooser_mutex());
    chooser_slot() = std::move(chooser);
}

bool has_strategy_chooser() noexcept {
    const std::lock_guard lock(chooser_mutex());
    return static_cast<bool>(chooser_slot());
}

std::vector<double> estimate_rank_speeds(std::span<const ItemCost> costs, int ranks) {
    const auto p = static_cast<std::size_t>(std::max(ranks, 1));
    const auto usable = [&](const ItemCost& cost) {
        return cost.rank >= 0 && static_cast<std::size_t>(cost.rank) < p && std::isfinite(cost.seconds) &&
               cost.seconds > 0.0;
    };
    // One equation x_q - x_r = log(t_a / t_b) per pair of neighbours a (on rank r), b (on rank q),
    // x = log(speed): a rank twice as fast takes half the time for the same work.
    struct Equation {
        std::size_t r, q;
        double d;
    };
    std::vector<Equation> equations;
    for (std::size_t i = 0; i + 1 < costs.size(); ++i) {
        const ItemCost& a = costs[i];
        const ItemCost& b = costs[i + 1];
        if (usable(a) && usable(b) && a.rank != b.rank)
            equations.push_back({static_cast<std::size_t>(a.rank), static_cast<std::size_t>(b.rank),
                                 std::log(a.seconds / b.seconds)});
    }
    // Least squares by Gauss-Seidel sweeps: each x_k the mean of what its equations say it is. The
    // sum of squares is convex, each sweep lowers it, and a few hundred sweeps settle P <= 10^4.
    std::vector<std::vector<std::pair<std::size_t, double>>> by_rank(p);  // (other rank, x_k - x_other)
    for (const Equation& e : equations) {
        by_rank[e.q].emplace_back(e.r, e.d);
        by_rank[e.r].emplace_back(e.q, -e.d);
    }
    std::vector<double> x(p, 0.0);
    for (int sweep = 0; sweep < 300; ++sweep) {
        double change = 0.0;
        for (std::size_t k = 0; k < p; ++k) {
            if (by_rank[k].empty())
                continue;
            double sum = 0.0;
            for (const auto& [other, d] : by_rank[k])
                sum += x[other] + d;
            const double next = sum / static_cast<double>(by_rank[k].size());
            change = std::max(change, std::abs(next - x[k]));
            x[k] = next;
        }
        if (change < 1e-12)
            break;
    }
    // Ranks without neighbours on other ranks count at the mean of the others.
    std::vector<double> speeds(p, 1.0);
    double measured_sum = 0.0;
    std::size_t measured = 0;
    for (std::size_t k = 0; k < p; ++k) {
        if (!by_rank[k].empty()) {
            speeds[k] = std::exp(x[k]);
            measured_sum += speeds[k];
            ++measured;
        }
    }
    if (measured > 0) {
        const double mean = measured_sum / static_cast<double>(measured);
        for (std::size_t k = 0; k < p; ++k)
            speeds[k] = by_rank[k].empty() ? 1.0 : speeds[k] / mean;
    }
    const double total = std::accumulate(speeds.begin(), speeds.end(), 0.0);
    for (double& s : speeds)
        s *= static_cast<double>(p) / total;
    return speeds;
}

}  // namespace wq

namespace wq::detail {

namespace {

// Rank 0's decision, and what the run records.
struct Decision {
    std::string strategy;
    std::string chunk;
    bool record_costs = false;
    std::vector<CandidatePrediction> candidates;
    std::string why;
};

// The documented default: master_worker with the caller's chunk policy (default_chunk_policy unless
// set), because it balances any cost profile without knowing it.
Decision fallback(const Options& options, std::string why) {
    Decision d;
    d.strategy = std::string(strategy_name(StrategyKind::master_worker));
    d.chunk = options.chunk.name();
    d.why = std::move(why) + "; using the default, master_worker with " + d.chunk;
    return d;
}

std::string format_s(double seconds) {
    char text[32];
    std::snprintf(text, sizeof text, "%.4g s", seconds);
    return text;
}

Decision decide(int ranks, std::size_t items, const Options& options) {
    const std::vector<ItemCost>* costs = options.loop ? &options.loop->costs : nullptr;
    Decision d;
    if (clock_source_override.load(std::memory_order_relaxed) != nullptr) {
        d = fallback(options, "strategy auto cannot simulate inside a simulation");
    } else if (items == 0) {
        d = fallback(options, "strategy auto has nothing to choose for 0 items");
    } else if (costs == nullptr || costs->empty()) {
        d = fallback(options, "strategy auto has no cost map yet (a first call, or no Options::loop)");
    } else if (costs->size() != items) {
        d = fallback(options, "strategy auto's cost map has " + std::to_string(costs->size()) +
                                  " items, this run " + std::to_string(items));
    } else if (!has_strategy_chooser()) {
        d = fallback(options,
                     "strategy auto has no simulator here (libwq without SimGrid, or "
                     "wq::sim::enable_auto_strategy() not called)");
    } else {
        // Speeds: measured per rank where the map comes from as many ranks; otherwise the map's own
        // ranks' speeds only correct its costs, and this job's ranks count as equal.
        int map_ranks = 0;
        for (const ItemCost& cost : *costs)
            map_ranks = std::max(map_ranks, cost.rank + 1);
        const std::vector<double> map_speeds = estimate_rank_speeds(*costs, std::max(map_ranks, 1));
        AutoProblem problem;
        problem.items = items;
        problem.ranks = ranks;
        problem.options = options;
        problem.options.loop = nullptr;
        problem.options.on_progress = nullptr;
        problem.rank_speeds = map_ranks == ranks ? map_speeds : std::vector<double>(ranks, 1.0);
        problem.item_s.resize(items);
        double total_s = 0.0;
        for (std::size_t i = 0; i < items; ++i) {
            const ItemCost& cost = (*costs)[i];
            const double speed = cost.rank >= 0 && cost.rank < map_ranks
                                     ? map_speeds[static_cast<std::size_t>(cost.rank)]
                                     : 1.0;
            problem.item_s[i] =
                std::isfinite(cost.seconds) && cost.seconds > 0.0 ? cost.seconds * speed : 0.0;
            total_s += problem.item_s[i];
        }
        const double speed_sum = std::accumulate(problem.rank_speeds.begin(), problem.rank_speeds.end(), 0.0);
        problem.budget_s = options.auto_budget * total_s / speed_sum;
        try {
            AutoChoice choice = installed_chooser()(problem);
            (void)parse_strategy(choice.strategy);  // a chooser's mistake must not reach the handshake
            d.strategy = std::move(choice.strategy);
            d.chunk = choice.chunk.empty() ? options.chunk.name() : std::move(choice.chunk);
            d.candidates = std::move(choice.candidates);
            d.why = std::move(choice.why);
            if (d.strategy != strategy_name(StrategyKind::master_worker))
                d.chunk = options.chunk.name();  // unused; keeps the handshake's comparison simple
        } catch (const std::exception& e) {
            d = fallback(options, std::string("strategy auto's simulation failed (") + e.what() + ")");
        }
        if (d.why.empty())
            d.why = "strategy auto chose " + d.strategy + " (the run's ideal is " +
                    format_s(total_s / speed_sum) + ")";
    }
    d.record_costs = options.record_costs || options.loop != nullptr;
    return d;
}

Bytes encode_decision(const Decision& d) {
    const std::string text = d.strategy + '\n' + d.chunk + '\n' + (d.record_costs ? "1" : "0");
    Bytes bytes(text.size());
    std::transform(text.begin(), text.end(), bytes.begin(), [](char c) { return static_cast<std::byte>(c); });
    return bytes;
}

Decision decode_decision(const Bytes& bytes) {
    std::string text(bytes.size(), '\0');
    std::transform(bytes.begin(), bytes.end(), text.begin(),
                   [](std::byte b) { return static_cast<char>(b); });
    const std::size_t a = text.find('\n');
    const std::size_t b = a == std::string::npos ? a : text.find('\n', a + 1);
    if (b == std::string::npos)
        throw ProtocolError("strategy auto: rank 0's decision is malformed");
    Decision d;
    d.strategy = text.substr(0, a);
    d.chunk = text.substr(a + 1, b - a - 1);
    d.record_costs = text.substr(b + 1) == "1";
    return d;
}

}  // namespace

RunReport run_resolving_auto(Transport& transport, std::size_t items, const ComputeFn& compute,
                             const DeliverFn& deliver, const Options& options,
                             std::string_view result_encoding) {
    if (!options.strategy.is_auto())
        return run_erased(transport, items, compute, deliver, options, result_encoding);
    if (!(options.auto_budget > 0.0 && options.auto_budget <= 1.0))
        throw ConfigError("Options::auto_budget must be in (0, 1], not " +
                          std::to_string(options.auto_budget));

    Decision decision;
    Bytes shared;
    if (transport.rank() == 0) {
        decision = decide(transport.size(), items, options);
        std::fprintf(stderr, "wq: %s\n", decision.why.c_str());
        shared = encode_decision(decision);
    }
    shared = share_from_rank0(transport, std::move(shared));
    const Decision agreed = decode_decision(shared);

    Options chosen = options;
    chosen.strategy = agreed.strategy;
    chosen.chunk = agreed.chunk;
    chosen.record_costs = agreed.record_costs;
    RunReport report = run_erased(transport, items, compute, deliver, chosen, result_encoding);
    report.chosen_strategy = agreed.strategy;
    if (agreed.strategy == strategy_name(StrategyKind::master_worker))
        report.chosen_chunk = agreed.chunk;
    if (transport.rank() == 0) {
        report.candidates = std::move(decision.candidates);
        report.auto_note = std::move(decision.why);
        if (options.loop && report.costs.size() == items) {
            // The next call of the loop simulates on what this one measured.
            if (options.record_costs)
                options.loop->costs = report.costs;
            else
                options.loop->costs = std::move(report.costs), report.costs.clear();
        }
    }
    return report;
}

}  // namespace wq::detail
