// static_cyclic: item i goes to rank i mod P (report section 4.2.2, "interleaved rows"). Spreads
// expensive regions of the index space over all ranks, at the price of one result message per item.

#include "static_cyclic.hpp"

namespace wq::detail {

void StaticCyclic::work(WorkerContext& context) {
    const auto stride = static_cast<std::size_t>(context.size());
    for (auto item = static_cast<std::size_t>(context.rank()); item < context.items(); item += stride) {
        if (auto message = context.poll())
            unexpected_message("static_cyclic", *message);
        context.compute(Range{item, 1});
    }
}

}  // namespace wq::detail
