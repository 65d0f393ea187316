#pragma once
#include "../core/run_context.hpp"

namespace wq::detail {

/// A seeded random permutation of the items, dealt out in equal blocks.
class RandomStatic final : public StrategyImpl {
public:
    void work(WorkerContext& context) override;
};

}  // namespace wq::detail
