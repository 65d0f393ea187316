#pragma once
#include "../core/run_context.hpp"

namespace wq::detail {

/// Self-scheduling: workers ask rank 0's master for chunks sized by a chunk policy.
class MasterWorker final : public StrategyImpl {
public:
    void work(WorkerContext& context) override;
    [[nodiscard]] std::unique_ptr<CoordinatorRole> coordinator_role() const override;
};

}  // namespace wq::detail
