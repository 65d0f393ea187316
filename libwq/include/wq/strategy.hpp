#pragma once
/// @file
/// Which strategy schedules a run: chosen in code from wq::StrategyKind, or by name at run time (a
/// command line), with the same type.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace wq {

/// The scheduling strategies of libwq.
enum class StrategyKind {
    static_block,   ///< Rank r computes the r-th contiguous block of items; no scheduling messages.
    static_cyclic,  ///< Item i goes to rank i mod P; expensive regions are spread over the ranks.
    random,         ///< Rank r computes the r-th block of a seeded permutation of the items.
    master_worker,  ///< Self-scheduling: workers ask rank 0 for chunks sized by a ChunkPolicy.
    work_stealing,  ///< Static blocks to start; ranks that run dry steal the back half of a victim's.
    adaptive,       ///< Static blocks to start; rank 0 moves unstarted items from slow to fast ranks.
};

/// The name of `kind` ("master_worker", ...), as strategy_names() lists it.
[[nodiscard]] std::string_view strategy_name(StrategyKind kind) noexcept;

/// The names Strategy accepts, for --help texts and error messages.
[[nodiscard]] std::vector<std::string> strategy_names();

/// The strategy of a run (Options::strategy). Converts implicitly from a StrategyKind and from a
/// name, so `options.strategy = wq::StrategyKind::adaptive` and `options.strategy = argv[1]` both
/// work. A name is checked when the run starts, on every rank, so an unknown one gives
/// wq::ConfigError on every rank alike instead of on the ranks that happened to look first.
class Strategy {
public:
    /// master_worker, the default.
    Strategy() : Strategy(StrategyKind::master_worker) {}
    /// The strategy `kind`.
    Strategy(StrategyKind kind);  // NOLINT(google-explicit-constructor): a strategy is its kind
    /// The strategy called `name` (one of strategy_names()); an unknown name is reported when the run
    /// starts.
    Strategy(std::string name);  // NOLINT(google-explicit-constructor): names come from command lines
    /// As Strategy(std::string).
    Strategy(const char* name) : Strategy(std::string(name)) {}  // NOLINT(google-explicit-constructor)

    /// The kind, or nothing if the name is not one of strategy_names().
    [[nodiscard]] std::optional<StrategyKind> kind() const noexcept { return _kind; }
    /// Whether this is "auto": the strategy chosen by simulation when the run starts
    /// (wq/auto_strategy.hpp). kind() is then empty.
    [[nodiscard]] bool is_auto() const noexcept { return _name == "auto"; }
    /// The name, as given or as strategy_name() spells the kind.
    [[nodiscard]] const std::string& name() const noexcept { return _name; }

    friend bool operator==(const Strategy& a, const Strategy& b) { return a._name == b._name; }

private:
    std::string _name;
    std::optional<StrategyKind> _kind;
};

/// The kind called `name`; throws wq::ConfigError naming the known strategies if there is none.
[[nodiscard]] StrategyKind parse_strategy(std::string_view name);

}  // namespace wq
