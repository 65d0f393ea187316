// wq_simulate: runs one libwq strategy over simulated ranks (wq::sim, SimGrid) on items whose costs
// come from a cost file or a cost model, and reports the simulated makespan, the efficiency and what
// the messages cost, as text or one JSON object.
//
// Exit status: 0 on success, 2 for bad input (one sentence on stderr), 1 for any other failure.

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <fstream>
#include <iostream>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#include <malloc.h>
#include <nlohmann/json.hpp>

#include <wq/auto_strategy.hpp>
#include <wq/error.hpp>
#include <wq/run.hpp>
#include <wq/sim_choose.hpp>
#include <wq/sim_transport.hpp>

#include "item_costs.hpp"
#include "options.hpp"

namespace {

constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;

using wq_simulate::Options;

struct Spread {
    double min = 0.0;
    double mean = 0.0;
    double max = 0.0;
};

Spread spread_of(const std::vector<double>& values) {
    if (values.empty())
        return {};
    const auto [low, high] = std::minmax_element(values.begin(), values.end());
    return {*low, std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size()),
            *high};
}

nlohmann::json to_json(const Spread& spread) {
    return {{"min", spread.min}, {"mean", spread.mean}, {"max", spread.max}};
}

// The run: every rank maps the items; an item's body charges its cost on the rank's host and returns
// result_bytes of bytes, which rank 0 drops as they arrive (a run of 100,000 rows would not fit).
struct Outcome {
    wq::sim::Result sim;
    wq::RunReport report;      // rank 0's
    double delivered_s = 0.0;  // simulated time at which the last result reached rank 0's sink
};

Outcome simulate(const Options& options, const std::vector<double>& costs, const wq::Options& run) {
    Outcome outcome;
    const std::size_t result_bytes = options.result_bytes;
    outcome.sim = wq::sim::run(options.sim, options.ranks, [&](wq::Transport& transport, int rank) {
        wq::RunReport report = wq::map_to(
            transport, costs.size(),
            [&](std::size_t item) {
                wq::sim::compute(costs[item]);
                return std::vector<std::uint8_t>(result_bytes);
            },
            [&](std::size_t, std::vector<std::uint8_t>&&) { outcome.delivered_s = wq::sim::now_s(); }, run);
        if (rank == 0)
            outcome.report = std::move(report);
    });
    return outcome;
}

// What ranks could give in [0, until_s], in seconds of a nominal-speed rank: each rank's time less
// its stalls (a dead rank's from its death on), divided by its slowdown. The work over this is the
// efficiency over the live ranks: 1 when every rank that was there computed unique items all along.
double available_rank_s(const Options& options, double until_s) {
    double total_s = 0.0;
    for (int r = 0; r < options.ranks; ++r) {
        double available_s = until_s;
        for (const wq::sim::Stall& stall : options.sim.stalls) {
            if (stall.rank == r)
                available_s -= std::max(0.0, std::min(until_s, stall.at_s + stall.duration_s) - stall.at_s);
        }
        double factor = 1.0;
        for (const wq::sim::Slowdown& slow : options.sim.slowdowns) {
            if (slow.rank == r)
                factor = slow.factor;
        }
        total_s += std::max(0.0, available_s) / factor;
    }
    return total_s;
}

// The results; nothing of the real machine in them, so that two runs print the same bytes.
nlohmann::json results_json(const Options& options, const std::vector<double>& costs,
                            const Outcome& outcome) {
    const wq::sim::Result& sim = outcome.sim;
    const double work_s = std::accumulate(costs.begin(), costs.end(), 0.0);
    std::uint64_t messages = 0;
    std::uint64_t bytes = 0;
    std::vector<double> busy_s;
    std::vector<double> idle_s;
    std::vector<double> messaging_s;
    for (const wq::sim::RankResult& rank : sim.ranks) {
        messages += rank.messages_sent;
        bytes += rank.bytes_sent;
        const double busy = rank.compute_s + rank.messaging_s;
        busy_s.push_back(busy);
        idle_s.push_back(std::max(0.0, sim.makespan_s - busy));
        messaging_s.push_back(rank.messaging_s);
    }
    const wq::sim::RankResult& master = sim.ranks.front();
    const std::vector<int>& left_behind = outcome.report.left_behind;
    const auto is_left_behind = [&](int rank) {
        return std::find(left_behind.begin(), left_behind.end(), rank) != left_behind.end();
    };
    // The run ends when its last rank returns, but for the ranks it ended without (a stalled one may
    // return long after; a dead one never does).
    double makespan_s = 0.0;
    std::vector<int> dead;
    std::size_t reissued = 0;
    std::size_t duplicates = 0;
    for (const wq::sim::RankResult& rank : sim.ranks) {
        if (rank.dead)
            dead.push_back(rank.rank);
        else if (!is_left_behind(rank.rank))
            makespan_s = std::max(makespan_s, rank.end_s);
    }
    for (const wq::RankStats& stats : outcome.report.ranks) {
        reissued += stats.reissued_items;
        duplicates += stats.duplicate_items;
    }
    const double live_s = available_rank_s(options, outcome.delivered_s);
    const auto share = [&](double seconds) {
        return makespan_s > 0.0 ? seconds / makespan_s : 0.0;
    };
    nlohmann::json json = {
        {"ranks", options.ranks},
        {"strategy", options.strategy},
        {"chunk", options.chunk},
        {"prefetch", options.wq.prefetch},
        {"group_size", options.wq.group_size},
        {"coordinator", std::string(wq::coordinator_mode_name(outcome.report.coordinator))},
        {"network", options.sim.network == wq::sim::Network::fifo ? "fifo" : "sharing"},
        {"items", costs.size()},
        {"work_s", work_s},
        {"makespan_s", makespan_s},
        {"efficiency", makespan_s > 0.0 ? work_s / (static_cast<double>(options.ranks) * makespan_s) : 0.0},
        {"delivered_s", outcome.delivered_s},
        {"live_efficiency", live_s > 0.0 ? work_s / live_s : 0.0},
        {"reissue", options.wq.reissue},
        {"left_behind", left_behind},
        {"dead", dead},
        {"last_rank_end_s", sim.makespan_s},
        {"reissued_items", reissued},
        {"duplicate_items", duplicates},
        {"messages", messages},
        {"bytes", bytes},
        {"busy_s", to_json(spread_of(busy_s))},
        {"idle_s", to_json(spread_of(idle_s))},
        {"messaging_s", to_json(spread_of(messaging_s))},
        {"master",
         {{"compute_s", master.compute_s},
          {"messaging_s", master.messaging_s},
          {"busy_share", share(master.compute_s + master.messaging_s)},
          {"messaging_share", share(master.messaging_s)},
          {"messages_received", master.messages_received}}},
    };
    return json;
}

// --strategy auto, as a loop's second call: the first call (the default) records the costs, the chooser
// simulates every candidate on them with the rank speeds estimated from that map, and the choice runs
// on the true machine. Returns the choice's outcome; adds what happened to `json`.
Outcome simulate_auto(Options& options, const std::vector<double>& costs, nlohmann::json& auto_json) {
    wq::Options first = options.wq;
    first.strategy = wq::StrategyKind::master_worker;
    first.record_costs = true;
    const Outcome default_run = simulate(options, costs, first);

    wq::AutoProblem problem;
    problem.items = costs.size();
    problem.ranks = options.ranks;
    problem.options = options.wq;
    problem.result_bytes_per_item = static_cast<double>(options.result_bytes);
    const std::vector<wq::ItemCost>& measured = default_run.report.costs;
    problem.rank_speeds = wq::estimate_rank_speeds(measured, options.ranks);
    problem.item_s.resize(measured.size());
    for (std::size_t i = 0; i < measured.size(); ++i)
        problem.item_s[i] =
            measured[i].seconds * problem.rank_speeds[static_cast<std::size_t>(measured[i].rank)];
    problem.budget_s = 1e9;  // simulated runs: there is no real run to keep the choice under 1 % of
    wq::sim::Config machine = options.sim;
    machine.speed_spread = 0.0;  // the chooser knows only the speeds it estimated
    const auto start = std::chrono::steady_clock::now();
    const wq::AutoChoice choice = wq::sim::choose_strategy(problem, machine);
    const double choose_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    wq::Options chosen = options.wq;
    chosen.strategy = choice.strategy;
    if (!choice.chunk.empty())
        chosen.chunk = choice.chunk;
    const Outcome outcome = simulate(options, costs, chosen);
    options.strategy = choice.strategy;
    options.chunk = choice.chunk.empty() ? std::string("-") : choice.chunk;

    double predicted_s = 0.0;
    double predicted_default_s = 0.0;
    nlohmann::json candidates = nlohmann::json::array();
    for (const wq::CandidatePrediction& c : choice.candidates) {
        candidates.push_back(
            {{"strategy", c.strategy}, {"chunk", c.chunk}, {"predicted_makespan_s", c.predicted_makespan_s}});
        if (c.strategy == choice.strategy && (c.chunk == choice.chunk || c.strategy != "master_worker"))
            predicted_s = c.predicted_makespan_s;
    }
    predicted_default_s = choice.candidates.empty() ? 0.0 : choice.candidates.front().predicted_makespan_s;
    auto_json = {
        {"why", choice.why},
        {"default_makespan_s", default_run.sim.makespan_s},
        {"predicted_default_makespan_s", predicted_default_s},
        {"predicted_makespan_s", predicted_s},
        {"makespan_s", outcome.sim.makespan_s},
        // How much shorter than the default, as a fraction of the default's makespan.
        {"predicted_gain", predicted_default_s > 0.0 ? 1.0 - predicted_s / predicted_default_s : 0.0},
        {"gain",
         default_run.sim.makespan_s > 0.0 ? 1.0 - outcome.sim.makespan_s / default_run.sim.makespan_s : 0.0},
        {"choose_real_s", choose_s},
        {"estimated_speeds", to_json(spread_of(problem.rank_speeds))},
        {"candidates", candidates}};
    return outcome;
}

// --ranks-csv: where each rank's time went, for a look at leaders against members.
void write_ranks_csv(const std::string& path, const Outcome& outcome) {
    std::ofstream out(path);
    if (!out)
        throw std::runtime_error("cannot write " + path);
    out << "rank,end_s,compute_s,messaging_s,messages_sent,messages_received,items,chunks,run_s,stalled_s,"
           "dead,left_behind,reissued_items,duplicate_items\n";
    char line[256];
    for (const wq::sim::RankResult& rank : outcome.sim.ranks) {
        const auto r = static_cast<std::size_t>(rank.rank);
        const wq::RankStats stats =
            r < outcome.report.ranks.size() ? outcome.report.ranks[r] : wq::RankStats{};
        const std::vector<int>& behind = outcome.report.left_behind;
        const bool left = std::find(behind.begin(), behind.end(), rank.rank) != behind.end();
        std::snprintf(line, sizeof line, "%d,%.9f,%.9f,%.9f,%llu,%llu,%llu,%llu,%.9f,%.9f,%d,%d,%zu,%zu\n",
                      rank.rank, rank.end_s, rank.compute_s, rank.messaging_s,
                      static_cast<unsigned long long>(rank.messages_sent),
                      static_cast<unsigned long long>(rank.messages_received),
                      static_cast<unsigned long long>(stats.items),
                      static_cast<unsigned long long>(stats.chunks), stats.wall_s, rank.stalled_s,
                      rank.dead ? 1 : 0, left ? 1 : 0, stats.reissued_items, stats.duplicate_items);
        out << line;
    }
    if (!out.flush())
        throw std::runtime_error("cannot write " + path);
}

void print_text(const nlohmann::json& json, double real_s) {
    std::printf("%d ranks, %s (chunk %s, coordinator %s), %zu items, %.6g s of work\n",
                json["ranks"].get<int>(), json["strategy"].get<std::string>().c_str(),
                json["chunk"].get<std::string>().c_str(), json["coordinator"].get<std::string>().c_str(),
                json["items"].get<std::size_t>(), json["work_s"].get<double>());
    std::printf("makespan %.6f s simulated, efficiency %.4f\n", json["makespan_s"].get<double>(),
                json["efficiency"].get<double>());
    const auto ranks_text = [](const nlohmann::json& list) {
        std::string text;
        for (const auto& rank : list)
            text += (text.empty() ? "" : ",") + std::to_string(rank.get<int>());
        return text.empty() ? std::string("none") : text;
    };
    std::printf(
        "last result at %.6f s, efficiency over the live ranks %.4f; re-issue %s: %zu items "
        "re-issued, %zu duplicates dropped\n",
        json["delivered_s"].get<double>(), json["live_efficiency"].get<double>(),
        json["reissue"].get<bool>() ? "on" : "off", json["reissued_items"].get<std::size_t>(),
        json["duplicate_items"].get<std::size_t>());
    if (!json["left_behind"].empty() || !json["dead"].empty()) {
        std::printf("left behind: %s; dead: %s\n", ranks_text(json["left_behind"]).c_str(),
                    ranks_text(json["dead"]).c_str());
    }
    std::printf("%llu messages, %llu bytes; rank 0 busy %.1f %% (messages %.1f %%)\n",
                static_cast<unsigned long long>(json["messages"].get<std::uint64_t>()),
                static_cast<unsigned long long>(json["bytes"].get<std::uint64_t>()),
                100.0 * json["master"]["busy_share"].get<double>(),
                100.0 * json["master"]["messaging_share"].get<double>());
    std::printf("simulated in %.2f s of real time\n", real_s);
}

}  // namespace

int main(int argc, char** argv) {
    // Result pieces of up to 1 MiB are made and freed all the time: keep them on the heap instead of
    // mapping and unmapping each (glibc maps blocks from 128 KiB), whose page faults cost more than
    // the simulation.
    (void)mallopt(M_MMAP_THRESHOLD, 256 << 20);
    (void)mallopt(M_TRIM_THRESHOLD, 512 << 20);
    try {
        std::optional<Options> options = wq_simulate::parse_options(argc, argv);
        if (!options)
            return 0;
        const std::vector<double> costs = options->costs_file
                                              ? wq_simulate::read_cost_file(*options->costs_file)
                                              : wq_simulate::model_costs(options->cost_model, options->items,
                                                                         options->seed, options->tiles);
        const auto start = std::chrono::steady_clock::now();
        nlohmann::json auto_json;
        const Outcome outcome = options->wq.strategy.is_auto() ? simulate_auto(*options, costs, auto_json)
                                                               : simulate(*options, costs, options->wq);
        const double real_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        nlohmann::json json = results_json(*options, costs, outcome);
        if (!auto_json.is_null())
            json["auto"] = auto_json;
        if (options->ranks_csv)
            write_ranks_csv(*options->ranks_csv, outcome);
        if (options->json)
            std::cout << json.dump() << '\n';
        else
            print_text(json, real_s);
        if (!auto_json.is_null() && !options->json) {
            std::printf("auto: %s\n", auto_json["why"].get<std::string>().c_str());
            std::printf(
                "auto: the default's makespan %.6f s (predicted %.6f s), the choice's %.6f s "
                "(predicted %.6f s): %.2f %% shorter (predicted %.2f %%)\n",
                auto_json["default_makespan_s"].get<double>(),
                auto_json["predicted_default_makespan_s"].get<double>(),
                auto_json["makespan_s"].get<double>(), auto_json["predicted_makespan_s"].get<double>(),
                100.0 * auto_json["gain"].get<double>(), 100.0 * auto_json["predicted_gain"].get<double>());
        }
        return 0;
    } catch (const wq_simulate::UsageError& e) {
        std::cerr << "wq_simulate: " << e.what() << '\n';
        return kExitUsage;
    } catch (const wq::ConfigError& e) {
        std::cerr << "wq_simulate: " << e.what() << '\n';
        return kExitUsage;
    } catch (const std::exception& e) {
        std::cerr << "wq_simulate: " << e.what() << '\n';
        return kExitFailure;
    }
}
