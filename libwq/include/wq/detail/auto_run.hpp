#pragma once
/// @file
/// The front end's entry into the engine: strategy "auto" (wq/auto_strategy.hpp) resolved into a
/// strategy, then detail::run_erased().

#include <wq/detail/engine.hpp>

namespace wq::detail {

/// run_erased() with Options::strategy "auto" replaced by the choice of rank 0's StrategyChooser,
/// shared with every rank before the run; any other strategy goes straight to run_erased().
/// Collective, with run_erased()'s guarantees.
RunReport run_resolving_auto(Transport& transport, std::size_t items, const ComputeFn& compute,
                             const DeliverFn& deliver, const Options& options,
                             const ResultEncoding& result_encoding);

}  // namespace wq::detail
