#pragma once
#include "../core/run_context.hpp"

namespace wq::detail {

/// Item i to rank i mod P.
class StaticCyclic final : public StrategyImpl {
public:
    void work(WorkerContext& context) override;
};

}  // namespace wq::detail
