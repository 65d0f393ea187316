// Names of the strategies and coordinator modes.

#include <string>

#include <wq/error.hpp>
#include <wq/options.hpp>
#include <wq/strategy.hpp>

namespace wq {
namespace {

constexpr StrategyKind all_kinds[] = {StrategyKind::static_block,  StrategyKind::static_cyclic,
                                      StrategyKind::random,        StrategyKind::master_worker,
                                      StrategyKind::work_stealing, StrategyKind::adaptive};

std::optional<StrategyKind> find_strategy(std::string_view name) {
    for (StrategyKind kind : all_kinds) {
        if (strategy_name(kind) == name)
            return kind;
    }
    return std::nullopt;
}

}  // namespace

std::string_view strategy_name(StrategyKind kind) noexcept {
    switch (kind) {
        case StrategyKind::static_block:
            return "static_block";
        case StrategyKind::static_cyclic:
            return "static_cyclic";
        case StrategyKind::random:
            return "random";
        case StrategyKind::master_worker:
            return "master_worker";
        case StrategyKind::work_stealing:
            return "work_stealing";
        case StrategyKind::adaptive:
            return "adaptive";
    }
    return "unknown";
}

std::vector<std::string> strategy_names() {
    std::vector<std::string> names;
    for (StrategyKind kind : all_kinds)
        names.emplace_back(strategy_name(kind));
    return names;
}

StrategyKind parse_strategy(std::string_view name) {
    if (auto kind = find_strategy(name))
        return *kind;
    std::string known;
    for (const auto& n : strategy_names())
        known += (known.empty() ? "" : ", ") + n;
    throw ConfigError("unknown strategy '" + std::string(name) + "' (expected one of: " + known + ")");
}

Strategy::Strategy(StrategyKind kind) : _name(strategy_name(kind)), _kind(kind) {}

Strategy::Strategy(std::string name) : _name(std::move(name)), _kind(find_strategy(_name)) {}

std::string_view coordinator_mode_name(CoordinatorMode mode) noexcept {
    switch (mode) {
        case CoordinatorMode::automatic:
            return "auto";
        case CoordinatorMode::thread:
            return "thread";
        case CoordinatorMode::inline_:
            return "inline";
        case CoordinatorMode::dedicated:
            return "dedicated";
    }
    return "unknown";
}

CoordinatorMode parse_coordinator_mode(std::string_view name) {
    for (CoordinatorMode mode : {CoordinatorMode::automatic, CoordinatorMode::thread,
                                 CoordinatorMode::inline_, CoordinatorMode::dedicated}) {
        if (coordinator_mode_name(mode) == name)
            return mode;
    }
    throw ConfigError("unknown coordinator mode '" + std::string(name) +
                      "' (expected one of: auto, thread, inline, dedicated)");
}

}  // namespace wq
