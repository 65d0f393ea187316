// The strategies by kind.

#include "../core/run_context.hpp"
#include "adaptive.hpp"
#include "master_worker.hpp"
#include "random.hpp"
#include "static_block.hpp"
#include "static_cyclic.hpp"
#include "work_stealing.hpp"

namespace wq::detail {

std::unique_ptr<StrategyImpl> make_strategy(StrategyKind kind) {
    switch (kind) {
        case StrategyKind::static_block:
            return std::make_unique<StaticBlock>();
        case StrategyKind::static_cyclic:
            return std::make_unique<StaticCyclic>();
        case StrategyKind::random:
            return std::make_unique<RandomStatic>();
        case StrategyKind::master_worker:
            return std::make_unique<MasterWorker>();
        case StrategyKind::work_stealing:
            return std::make_unique<WorkStealing>();
        case StrategyKind::adaptive:
            return std::make_unique<Adaptive>();
    }
    throw ConfigError("unknown strategy kind " + std::to_string(static_cast<int>(kind)));
}

}  // namespace wq::detail
