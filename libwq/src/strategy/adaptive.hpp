#pragma once
// adaptive: every rank owns a vector of items, initially its static block; rank 0's coordinator
// learns each rank's rate from the results it collects and moves not-yet-started items from the tails
// of slow ranks' vectors to fast ranks so that all finish together (report section 4.2.3, its last
// proposal). The algorithm and its message protocol are described in adaptive.cpp.

#include <vector>

#include "../core/run_context.hpp"

namespace wq::detail {

/// Dynamic reassignment of statically assigned items (see adaptive.cpp).
class Adaptive final : public StrategyImpl {
public:
    /// Computes this rank's block, then whatever it is handed, item by item, until the coordinator
    /// says stop; gives up items from its tail when asked.
    void work(WorkerContext& context) override;
    /// The rebalancing coordinator on rank 0.
    [[nodiscard]] std::unique_ptr<CoordinatorRole> coordinator_role() const override;
};

// The adaptive strategy's messages are the ad_ tags of messages.hpp; adaptive.cpp says when each is
// sent.

}  // namespace wq::detail
