#pragma once
#include "../core/run_context.hpp"

namespace wq::detail {

/// Contiguous blocks of items, one per rank.
class StaticBlock final : public StrategyImpl {
public:
    void work(WorkerContext& context) override;
};

}  // namespace wq::detail
