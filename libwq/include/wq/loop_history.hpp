#pragma once
/// @file
/// What libwq remembers from one call of a loop to the next (not to be confused with wq/loop.hpp,
/// the loop interface that asks for ranges). Scientific codes often call the same
/// parallel loop once per time step of an outer loop; give every call of that loop the same
/// LoopHistory (Options::loop) and libwq learns from the calls before:
/// @code
///   auto loop = std::make_shared<wq::LoopHistory>();
///   wq::Options options;
///   options.loop = loop;
///   options.strategy = "auto";  // or master_worker with options.chunk = "awf"
///   for (int step = 0; step < steps; ++step)
///       wq::map_to(transport, cells, body, sink, options);
/// @endcode
/// - chunk policy "awf" (wq/chunk/awf_time_step.hpp) keeps its weights here between steps;
/// - strategy "auto" (wq/auto_strategy.hpp) simulates the candidates on the costs the last call
///   recorded (`costs`), and records them for the next call.
/// Only rank 0's history is used; the other ranks may pass one or not. Not thread-safe: one call at a
/// time per history.

#include <cstddef>
#include <string>
#include <vector>

#include <wq/chunk/awf_time_step.hpp>
#include <wq/stats.hpp>

namespace wq {

/// The memory of one loop across its calls (see the file comment).
struct LoopHistory {
    /// The cost map that strategy "auto" simulates: each item's seconds and the rank that computed it,
    /// indexed by item. Filled by each call made with strategy "auto" (from RunReport::costs), or by the
    /// application before the first call (a cost file of an earlier run). A map of another item count
    /// than the call's is not used.
    std::vector<ItemCost> costs;
    /// The mean bytes of an item's encoded result in the last call made with strategy "auto" (the
    /// ranks' RunReport result_bytes over the items they computed), for its simulations; 0 until then.
    double result_bytes_per_item = 0.0;
    /// Policy "awf": the weighted sums of the time steps so far and the current step's.
    chunk::AwfTimeSteps awf;
};

}  // namespace wq
