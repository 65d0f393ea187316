// random: the report's random-pixel idea (section 4.2.4) done right. The report let every process
// draw pixels from its own generator, so pixels were computed twice or not at all and a poor
// generator striped the image. Here the ranks share one seeded permutation of the items
// (permutation.hpp) and rank r computes the r-th block of it: every item exactly once,
// expensive regions spread over all ranks, no communication to agree on it.

#include "random.hpp"

#include "permutation.hpp"
#include "static_share.hpp"

namespace wq::detail {

void RandomStatic::work(WorkerContext& context) {
    const RandomPermutation permutation(context.items(), context.options().seed);
    const Range positions = block_of(context.items(), context.size(), context.rank());
    for (std::size_t position = positions.first; position < positions.end(); ++position) {
        if (auto message = context.poll())
            unexpected_message("random", *message);
        context.compute(Range{permutation(position), 1});
    }
}

}  // namespace wq::detail
