#pragma once
/// @file
/// Strategy "auto": the strategy and chunk policy of a run chosen by simulating every candidate on the
/// run's cost map, rank count and rank speeds, after Mohammed and Ciorba's SiL and SimAS (A. Mohammed
/// and F. M. Ciorba, "SiL: An Approach for Adjusting Applications to Heterogeneous Systems Under
/// Perturbations", Euro-Par 2018 Workshops, arXiv:1807.03577; "Simulation-assisted selection" in
/// DLS4LB): no single technique wins everywhere, and a simulation of the application's measured
/// characteristics picks well.
///
/// `options.strategy = "auto"` (or `--strategy auto`). Rank 0 takes the cost map from the loop's
/// history (Options::loop, LoopHistory::costs: what the last call of the same loop recorded, or what
/// the application loaded there from a cost file of an earlier run). It estimates each rank's speed from the
/// map where the map was measured on as many ranks (estimate_rank_speeds()), turns the costs into costs at
/// speed 1, and asks the installed StrategyChooser, which simulates the candidates (wq::sim's,
/// wq/sim_choose.hpp: SimGrid runs of the very same strategy code) and picks the shortest predicted makespan.
/// Every rank then runs with the choice. Rank 0 says which and why on stderr and in RunReport
/// (chosen_strategy, chosen_chunk, candidates, auto_note).
///
/// Without a cost map (a first call), without a chooser (libwq built without SimGrid, or
/// wq::sim::enable_auto_strategy() not called), inside a simulation, or when the simulations would take
/// more than Options::auto_budget (1 %) of the run they serve, the run uses the documented default,
/// master_worker with default_chunk_policy, and says why. With a LoopHistory, a run of strategy "auto"
/// records its costs (Options::record_costs) for the next call.

#include <cstddef>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <wq/options.hpp>
#include <wq/stats.hpp>

namespace wq {

/// The name that asks for the choice by simulation.
inline constexpr std::string_view auto_strategy_name = "auto";

/// What a StrategyChooser is asked to decide.
struct AutoProblem {
    std::size_t items = 0;            ///< N.
    int ranks = 1;                    ///< The job's rank count.
    std::vector<double> item_s;       ///< Each item's cost in seconds on a rank of speed 1 (size N).
    std::vector<double> rank_speeds;  ///< Each rank's relative speed (size `ranks`, mean 1).
    Options options;                  ///< The caller's options (strategy "auto"); the knobs to keep.
    /// The mean bytes of an item's encoded result, which every candidate's simulation sends to rank 0
    /// as the run would (at 1024 ranks with 1536-byte results rank 0's link, not the items, sets the
    /// makespan). 0: simulated without results.
    double result_bytes_per_item = 0.0;
    double budget_s = 0.0;  ///< The most wall time the choice may take.
};

/// A chooser's answer.
struct AutoChoice {
    std::string strategy;                         ///< A name of strategy_names().
    std::string chunk;                            ///< The chunk policy (master_worker's; else unused).
    std::vector<CandidatePrediction> candidates;  ///< What was simulated, in the order tried.
    std::string why;                              ///< One sentence for stderr and RunReport::auto_note.
};

/// Decides for `problem`. Called on rank 0 only, between runs; what it throws is reported as a
/// warning and the default is used.
using StrategyChooser = std::function<AutoChoice(const AutoProblem& problem)>;

/// Installs the chooser that strategy "auto" asks (process-wide; null removes it). Not thread-safe
/// with a run of strategy "auto" in progress.
void set_strategy_chooser(StrategyChooser chooser);

/// Whether a chooser is installed.
[[nodiscard]] bool has_strategy_chooser() noexcept;

/// Each rank's speed relative to the mean (mean 1), estimated from a cost map in which every item was
/// computed once, by the rank `costs[i].rank`. Item i took t_i = c_i / s_r on its rank r; its work c_i
/// is estimated as the mean work of the items within 16 of it that other ranks computed (their times
/// times their ranks' speeds), and s_r moves halfway (in log space) to the geometric mean of c_i / t_i
/// over r's items; twelve rounds, from all speeds 1 (O(32 x 12 x N)). This needs no model of the costs:
/// neighbouring items of a smooth map (rows of an image) cost about the same, and independent costs average
/// out over the window. Ranks without items near another rank's get the mean. `ranks` >= 1; entries with a
/// rank outside [0, ranks) or a non-positive time are ignored.
[[nodiscard]] std::vector<double> estimate_rank_speeds(std::span<const ItemCost> costs, int ranks);

}  // namespace wq
