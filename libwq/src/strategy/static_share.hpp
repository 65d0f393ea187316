#pragma once
// Internal: the worker of every static strategy. It computes the ranges the strategy assigned to this
// rank, in pieces of at most Options::grain items so that results stream to rank 0 as they are made,
// and looks at its mailbox between pieces so that an abort stops it within one piece.

#include <vector>

#include "../core/run_context.hpp"

namespace wq::detail {

inline void compute_static_share(WorkerContext& context, const std::vector<Range>& share) {
    const std::size_t grain = context.options().grain;
    for (const Range& range : share) {
        for (std::size_t first = range.first; first < range.end(); first += grain) {
            if (auto message = context.poll())
                unexpected_message("a static strategy", *message);
            context.compute(Range{first, std::min(grain, range.end() - first)});
        }
    }
}

/// The block of rank `rank` of `ranks` when `items` are cut into contiguous blocks whose sizes differ
/// by at most one (the first items % ranks blocks are one larger).
inline Range block_of(std::size_t items, int ranks, int rank) {
    const auto p = static_cast<std::size_t>(ranks);
    const auto r = static_cast<std::size_t>(rank);
    const std::size_t base = items / p;
    const std::size_t extra = items % p;
    return Range{r * base + std::min(r, extra), base + (r < extra ? 1 : 0)};
}

}  // namespace wq::detail
