#pragma once
// Internal: the work_stealing strategy, and the pieces of it the tests look at (its message tags and
// the split of a victim's range). The algorithm is described in work_stealing.cpp.

#include "../core/run_context.hpp"

namespace wq::detail {

/// Receiver-initiated work stealing over ranges: every rank starts with its static block, computes it
/// from the front one item at a time, and a rank that has run dry takes the back half of another
/// rank's remaining range. Rank 0's coordinator detects termination by credit recovery.
class WorkStealing final : public StrategyImpl {
public:
    /// Computes, steals and answers steal requests until the coordinator releases this rank.
    void work(WorkerContext& context) override;
    /// The termination detector: counts returned items, sends terminate and release.
    [[nodiscard]] std::unique_ptr<CoordinatorRole> coordinator_role() const override;
};

// The messages of work_stealing are the ws_ tags of messages.hpp; work_stealing.cpp says when each
// is sent.

/// A victim's not-started range after a steal.
struct StealSplit {
    Range kept;    ///< The front, which the victim keeps.
    Range stolen;  ///< The back, which goes to the thief; empty if `rest` was.
};

/// Splits the items a victim has not started. Victims answer between items, before starting the next,
/// so `rest` includes the item the victim would start next. The thief gets the back floor(count/2):
/// the victim keeps the front half with that item, and both hold about equal work. A lone item goes to
/// the thief: the thief is idle, and a victim that still holds work when another rank has run dry is
/// likely the slower of the two (if they are equally fast, the item finishes one message later).
[[nodiscard]] constexpr StealSplit split_back_half(Range rest) noexcept {
    const std::size_t stolen = rest.count == 1 ? 1 : rest.count / 2;
    return {Range{rest.first, rest.count - stolen}, Range{rest.end() - stolen, stolen}};
}

}  // namespace wq::detail
