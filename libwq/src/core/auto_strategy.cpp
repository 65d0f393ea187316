// Strategy "auto" (wq/auto_strategy.hpp): rank 0 turns the loop's cost map into a problem for the
// installed chooser, which simulates the candidates; every rank then runs with the choice. The
// simulator itself is wq::sim's (src/sim/choose.cpp), installed by wq::sim::enable_auto_strategy(),
// so that libwq builds and runs without SimGrid: there "auto" is the default, with a warning.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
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
#include <wq/loop_history.hpp>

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

namespace {

// An item's work is estimated from the items within kWindow of it that other ranks computed.
constexpr std::size_t kWindow = 16;

bool usable(const ItemCost& cost, std::size_t ranks) {
    return cost.rank >= 0 && static_cast<std::size_t>(cost.rank) < ranks && std::isfinite(cost.seconds) &&
           cost.seconds > 0.0;
}

// Per rank, over its items i: the sum of x_i = log(c_i / t_i), the sum of their squares, and their
// count, with each c_i estimated from its neighbours at `speeds`. A rank's count does not depend on
// the speeds: 0 for a rank with no item near another rank's.
struct LogRatios {
    std::vector<double> sum;
    std::vector<double> squares;
    std::vector<std::size_t> count;
};

LogRatios log_ratios(std::span<const ItemCost> costs, const std::vector<double>& speeds) {
    const std::size_t p = speeds.size();
    LogRatios ratios{std::vector<double>(p, 0.0), std::vector<double>(p, 0.0),
                     std::vector<std::size_t>(p, 0)};
    for (std::size_t i = 0; i < costs.size(); ++i) {
        if (!usable(costs[i], p))
            continue;
        const int rank = costs[i].rank;
        double work_sum = 0.0;
        std::size_t neighbours = 0;
        const std::size_t first = i >= kWindow ? i - kWindow : 0;
        const std::size_t end = std::min(costs.size(), i + kWindow + 1);
        for (std::size_t j = first; j < end; ++j) {
            if (usable(costs[j], p) && costs[j].rank != rank) {
                work_sum += costs[j].seconds * speeds[static_cast<std::size_t>(costs[j].rank)];
                ++neighbours;
            }
        }
        if (neighbours == 0)
            continue;
        const auto r = static_cast<std::size_t>(rank);
        const double x = std::log(work_sum / static_cast<double>(neighbours) / costs[i].seconds);
        ratios.sum[r] += x;
        ratios.squares[r] += x * x;
        ++ratios.count[r];
    }
    return ratios;
}

// Empirical Bayes shrinkage of the log speeds towards their mean (B. Efron and C. Morris, "Data
// analysis using Stein's estimator and its generalizations", JASA 70(350), 1975): a rank's estimate
// is the mean of its items' log(c_i / t_i), each of which is noisy (a neighbour's work is not the
// item's, and its time includes what the rank did between items), so with few items a rank it
// spreads far wider than the ranks' true speeds (at 1024 ranks with 7.5 items each, 0.18 to 9.2
// where the truth was 0.7 to 1.3). Each log speed l_r is multiplied by tau^2 / (tau^2 + sigma^2 /
// n_r): sigma^2 the items' variance within a rank (pooled), tau^2 the ranks' own variance (what
// the spread of the l_r has beyond sigma^2 / n_r, at least 0). With many items a rank this changes
// nothing; with few it pulls the estimates to the mean. `at_speeds`: the items' ratios at `speeds`.
void shrink_towards_the_mean(std::vector<double>& speeds, const LogRatios& at_speeds) {
    const std::vector<std::size_t>& count = at_speeds.count;
    double within = 0.0;
    std::size_t within_df = 0;
    for (std::size_t r = 0; r < speeds.size(); ++r) {
        if (count[r] < 2)
            continue;
        const auto n = static_cast<double>(count[r]);
        within += std::max(0.0, at_speeds.squares[r] - at_speeds.sum[r] * at_speeds.sum[r] / n);
        within_df += count[r] - 1;
    }
    std::vector<double> logs;
    double noise = 0.0;  // the mean of sigma^2 / n_r over the measured ranks
    const double sigma2 = within_df > 0 ? within / static_cast<double>(within_df) : 0.0;
    for (std::size_t r = 0; r < speeds.size(); ++r) {
        if (count[r] > 0) {
            logs.push_back(std::log(speeds[r]));
            noise += sigma2 / static_cast<double>(count[r]);
        }
    }
    if (logs.size() < 2 || sigma2 <= 0.0)
        return;
    noise /= static_cast<double>(logs.size());
    const double mean = std::accumulate(logs.begin(), logs.end(), 0.0) / static_cast<double>(logs.size());
    double spread = 0.0;
    for (const double l : logs)
        spread += (l - mean) * (l - mean);
    spread /= static_cast<double>(logs.size() - 1);
    const double tau2 = std::max(0.0, spread - noise);
    for (std::size_t r = 0; r < speeds.size(); ++r) {
        if (count[r] == 0)
            continue;
        const double weight = tau2 / (tau2 + sigma2 / static_cast<double>(count[r]));
        speeds[r] = std::exp(mean + weight * (std::log(speeds[r]) - mean));
    }
}

}  // namespace

std::vector<double> estimate_rank_speeds(std::span<const ItemCost> costs, int ranks) {
    const auto p = static_cast<std::size_t>(std::max(ranks, 1));
    // Item i on rank r took t_i = c_i / s_r. Its work c_i is estimated from the items around it that
    // other ranks computed, at the speeds estimated so far; s_r is then the geometric mean of
    // c_i / t_i over r's items. Each round moves the speeds halfway (in log space) to that estimate:
    // a full step oscillates (two ranks: each one's estimate rests on the other's, and their ratio
    // would flip between 1 and the square of the truth), a half step converges.
    constexpr int kRounds = 12;
    std::vector<double> speeds(p, 1.0);
    for (int round = 0; round < kRounds; ++round) {
        const LogRatios ratios = log_ratios(costs, speeds);
        double mean = 0.0;
        std::size_t known = 0;
        for (std::size_t r = 0; r < p; ++r) {
            if (ratios.count[r] > 0) {
                speeds[r] =
                    std::sqrt(speeds[r] * std::exp(ratios.sum[r] / static_cast<double>(ratios.count[r])));
                mean += speeds[r];
                ++known;
            }
        }
        // Ranks without neighbours on other ranks count at the mean of the others: 1 after this.
        for (std::size_t r = 0; r < p; ++r)
            speeds[r] = ratios.count[r] > 0 ? speeds[r] / (mean / static_cast<double>(known)) : 1.0;
        if (known == 0)
            break;
    }
    shrink_towards_the_mean(speeds, log_ratios(costs, speeds));
    const double total = std::accumulate(speeds.begin(), speeds.end(), 0.0);
    for (double& s : speeds)
        s *= static_cast<double>(p) / total;
    return speeds;
}

}  // namespace wq

namespace wq::detail {

namespace {

// This thread's CPU time, in seconds.
double choice_cpu_s() {
    timespec now{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
    return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
}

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
    std::array<char, 32> text{};
    std::snprintf(text.data(), text.size(), "%.4g s", seconds);
    return text.data();
}

Decision decide(int ranks, std::size_t items, const Options& options) {
    const double start_cpu_s = choice_cpu_s();  // CPU time, as the chooser counts its budget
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
        problem.result_bytes_per_item = options.loop->result_bytes_per_item;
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
        // The budget covers the whole choice: what the speeds and costs took already counts.
        const double spent_s = choice_cpu_s() - start_cpu_s;
        problem.budget_s = std::max(0.0, options.auto_budget * total_s / speed_sum - spent_s);
        try {
            AutoChoice choice = installed_chooser()(problem);
            (void)parse_strategy(choice.strategy);  // a chooser's mistake must not reach the handshake
            d.strategy = std::move(choice.strategy);
            d.chunk = choice.chunk.empty() ? options.chunk.name() : choice.chunk;
            d.candidates = std::move(choice.candidates);
            d.why = std::move(choice.why);
            if (d.strategy != strategy_name(StrategyKind::master_worker))
                d.chunk = options.chunk.name();  // unused; keeps the handshake's comparison simple
        } catch (const std::exception& e) {
            d = fallback(options, std::string("strategy auto's chooser failed (") + e.what() + ")");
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
                             const ResultEncoding& result_encoding) {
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
        // Over the items computed, not the run's: copies (Options::reissue) send their bytes too,
        // and the candidates' simulations make their own copies.
        std::uint64_t bytes = 0;
        std::size_t computed = 0;
        for (const RankStats& rank : report.ranks) {
            bytes += rank.result_bytes;
            computed += rank.items;
        }
        if (options.loop && computed > 0)
            options.loop->result_bytes_per_item = static_cast<double>(bytes) / static_cast<double>(computed);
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
