#pragma once
/// @file
/// Strategy "auto"'s simulator (wq/auto_strategy.hpp): every candidate strategy and chunk policy run in
/// wq::sim (wq/sim_transport.hpp) on the problem's costs, rank count and rank speeds, the shortest
/// predicted makespan chosen. Part of the optional library wq::sim.
/// @code
///   wq::sim::enable_auto_strategy();   // once, before the first run of strategy "auto"
/// @endcode

#include <string>
#include <vector>

#include <wq/auto_strategy.hpp>
#include <wq/sim_transport.hpp>

namespace wq::sim {

/// A strategy and chunk policy to simulate.
struct Candidate {
    std::string strategy;  ///< A name of strategy_names().
    std::string chunk;     ///< master_worker's chunk policy; empty for the other strategies.
};

/// The candidates for `problem`, the default (master_worker with the problem's chunk policy) first so
/// that it wins ties: master_worker with every chunk policy without parameters, "wf" weighted by the
/// ranks' speeds when they differ, "fixed" is left out (mFSC is its parameter-free form) and so is
/// "awf" (within one call it is FAC2); then static_block, static_cyclic, random, work_stealing and
/// adaptive.
[[nodiscard]] std::vector<Candidate> auto_candidates(const AutoProblem& problem);

/// The simulated makespan of `candidate` on `problem`: a run of wq::for_each() whose body computes each
/// range's summed item_s, on the default cluster of `machine` with host_speeds = problem.rank_speeds,
/// with the problem's options (prefetch, group size, max message size and seed kept; the coordinator
/// inline, or dedicated if asked: a simulated rank has one thread). Throws what wq::sim::run() throws.
[[nodiscard]] double simulate_candidate(const AutoProblem& problem, const Candidate& candidate,
                                        const Config& machine = {});

/// Simulates the candidates, cheapest first, while the time spent stays within problem.budget_s
/// (a candidate whose simulation is predicted, from the ones before, not to fit is left out and noted),
/// and returns the shortest predicted makespan; if not even the first fits, the default, with a
/// warning in AutoChoice::why.
[[nodiscard]] AutoChoice choose_strategy(const AutoProblem& problem, const Config& machine = {});

/// Installs choose_strategy() (on the default machine) as libwq's StrategyChooser
/// (wq::set_strategy_chooser()).
void enable_auto_strategy();

}  // namespace wq::sim
